//! [`Fmu`]: an opened FMU — unpacked archive, parsed model description, loaded
//! binary — from which any number of instances are made.
#![forbid(unsafe_code)]

use crate::abi::{self, Library, LoadError, LoadSpec};
use crate::block::FmuBlock;
use crate::error::FmuError;
use crate::model::{self, FmiCausality, FmiVariability, FmiVersion, ModelDesc, ParseError, ValueKind};
use std::borrow::Cow;
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock, Weak};
use std::time::SystemTime;
use torsion_core::log::LogSink;
use torsion_core::output::{MAX_ARCHIVE_BYTES, MAX_ARCHIVE_ENTRIES, MAX_ENTRY_BYTES};
use torsion_core::{BlockSpec, Causality, Instance, VarSpec, VarType, Variability};
use torsion_fmi_schema::{self as schema, InterfaceKind, ReadErrorKind};

/// Where a torsion variable lives in the FMU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VarMap {
    /// The FMU's value reference (torsion's value reference is the row index).
    pub fmi_vr: u32,
    /// The C type it is exchanged with.
    pub kind: ValueKind,
    /// The model description gives a start value.
    pub has_start: bool,
    /// The start value is what the table holds (false for an Int64 / UInt64 start beyond ±2^53:
    /// the FMU keeps its own start value unless the variable is set).
    pub start_exact: bool,
    /// Row-major index of this element in its FMI 3 array (0 for a scalar).
    pub element: u32,
    /// Number of elements of the array (1 for a scalar); the array's rows are
    /// `row - element .. row - element + elements`, exchanged in one call with one value reference.
    pub elements: u32,
}

/// Options of [`Fmu::open_with`].
#[derive(Debug, Clone, Default)]
pub struct OpenOptions {
    /// Parent folder of the private temporary folder the archive is unpacked
    /// into (default: the system's temporary folder).
    pub temp_root: Option<PathBuf>,
}

/// Options of [`Fmu::instantiate_with`].
#[derive(Clone, Default)]
pub struct InstanceOptions {
    /// Where the instance's log messages go (default: [`torsion_core::log::global`]).
    pub log: Option<Arc<dyn LogSink>>,
    /// Pass `loggingOn = true` to the FMU: debug logging of every category
    /// (default off: the FMU then reports only errors and warnings, which is
    /// what the error messages need; debug logging of a chatty FMU can cost more
    /// than its model: torsion's exported FMUs log every call).
    pub debug_log: bool,
}

/// An opened FMU (see the crate doc). Shared (`Arc`) by its instances: the
/// binary stays loaded and the unpacked folder exists until the last instance
/// and the last `Arc<Fmu>` are gone; then the folder is removed.
pub struct Fmu {
    path: PathBuf,
    desc: ModelDesc,
    spec: BlockSpec,
    map: Vec<VarMap>,
    /// Co-Simulation or Model Exchange: how the instances are made and stepped.
    interface: InterfaceKind,
    pub(crate) lib: Arc<Library>,
    /// Every call into this binary is made under this lock (docs/fmi.md, "Threads"):
    /// FMI 3.0 allows different instances to run in parallel only in different
    /// processes (FMI 3.0.2 §2.2.1); FMI 2.0 allows different threads (FMI 2.0.4 §2.1),
    /// but FMUs that share state between instances are common, so torsion does not rely on it.
    pub(crate) call_lock: Option<Mutex<()>>,
    /// Names of the live instances.
    pub(crate) live: Mutex<Vec<String>>,
    resources: String,
    /// Last field: removed after the library is unloaded.
    dir: tempfile::TempDir,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu").field("path", &self.path).field("model", &self.desc.model_name).finish()
    }
}

/// An open FMU as [`Fmu::open_as`] identifies it: canonical path, modification time, size of
/// the file, and the interface.
pub(crate) type CacheKey = (PathBuf, Option<SystemTime>, u64, InterfaceKind);

/// The open FMU of each file, while it is alive, each behind a lock of its own.
type Slot = Arc<Mutex<Weak<Fmu>>>;

/// Number of files [`Fmu::loads_of`] counts loads of.
const COUNTED_FILES: usize = 1024;

/// Loads ([`Fmu::open_as`] that unpacked and loaded the file) per canonical path.
fn loads() -> &'static Mutex<HashMap<PathBuf, u64>> {
    static L: OnceLock<Mutex<HashMap<PathBuf, u64>>> = OnceLock::new();
    L.get_or_init(Default::default)
}

fn cache() -> &'static Mutex<HashMap<CacheKey, Slot>> {
    static C: OnceLock<Mutex<HashMap<CacheKey, Slot>>> = OnceLock::new();
    C.get_or_init(Default::default)
}

/// FMI 2.0 platform folder of this machine (`binaries/<platform>/`; the table of
/// [`torsion_fmi_schema::platform`]; `unknown` where the standard names none).
pub fn platform2() -> &'static str {
    schema::platform::folder(FmiVersion::Fmi2).unwrap_or("unknown")
}

/// FMI 3.0 platform tuple of this machine (`binaries/<arch>-<os>/`; `unknown` where the standard names none).
pub fn platform3() -> String {
    schema::platform::folder(FmiVersion::Fmi3).unwrap_or("unknown").to_string()
}

/// A zip error in words: a truncated or damaged archive says so (not "i/o error").
fn zip_why(e: &zip::result::ZipError) -> String {
    match e {
        zip::result::ZipError::Io(x) if x.kind() == std::io::ErrorKind::UnexpectedEof => {
            format!("the archive is truncated ({x})")
        }
        zip::result::ZipError::Io(x) => format!("not a zip file, or a truncated one ({x})"),
        e => e.to_string(),
    }
}

/// Refuse an archive with more than [`MAX_ARCHIVE_ENTRIES`] entries, an entry declaring
/// more than [`MAX_ENTRY_BYTES`] or all declaring more than [`MAX_ARCHIVE_BYTES`] —
/// before anything is unpacked (the declared sizes; [`extract_bounded`] holds them while
/// unpacking too).
fn check_entries<R: Read + std::io::Seek>(z: &mut zip::ZipArchive<R>) -> Result<(), String> {
    if z.len() > MAX_ARCHIVE_ENTRIES {
        return Err(format!("{} entries, more than the limit of {MAX_ARCHIVE_ENTRIES} entries per FMU", z.len()));
    }
    let mut total = 0u64;
    for i in 0..z.len() {
        let e = z.by_index_raw(i).map_err(|e| zip_why(&e))?;
        if e.size() > MAX_ENTRY_BYTES {
            return Err(format!(
                "entry '{}' declares {} bytes uncompressed, more than the limit of {MAX_ENTRY_BYTES} bytes per entry",
                torsion_core::clip_text(e.name(), torsion_core::MAX_ECHO_CHARS),
                e.size()
            ));
        }
        total = total.saturating_add(e.size());
    }
    if total > MAX_ARCHIVE_BYTES {
        return Err(format!(
            "its entries declare {total} bytes uncompressed in all, more than the limit of {MAX_ARCHIVE_BYTES} bytes per FMU"
        ));
    }
    Ok(())
}

/// Unpack every entry into `dir` (names kept inside it: `enclosed_name`), stopping an entry
/// that unpacks to more than it declared or past [`MAX_ENTRY_BYTES`], and the archive past
/// [`MAX_ARCHIVE_BYTES`] in all.
fn extract_bounded<R: Read + std::io::Seek>(z: &mut zip::ZipArchive<R>, dir: &Path) -> Result<(), String> {
    let mut total = 0u64;
    for i in 0..z.len() {
        let mut e = z.by_index(i).map_err(|e| zip_why(&e))?;
        let shown = torsion_core::clip_text(e.name(), torsion_core::MAX_ECHO_CHARS);
        let Some(rel) = e.enclosed_name() else {
            return Err(format!("entry '{shown}' has a path outside the archive's folder"));
        };
        let out = dir.join(rel);
        if e.is_dir() {
            std::fs::create_dir_all(&out).map_err(|x| format!("cannot create {}: {x}", out.display()))?;
            continue;
        }
        if let Some(parent) = out.parent() {
            std::fs::create_dir_all(parent).map_err(|x| format!("cannot create {}: {x}", parent.display()))?;
        }
        let bound = e.size().min(MAX_ENTRY_BYTES).min(MAX_ARCHIVE_BYTES - total.min(MAX_ARCHIVE_BYTES));
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&out)
            .map_err(|x| format!("cannot create {}: {x}", out.display()))?;
        let n = std::io::copy(&mut (&mut e).take(bound + 1), &mut f).map_err(|x| {
            if x.kind() == std::io::ErrorKind::UnexpectedEof {
                format!("entry '{shown}': the archive is truncated ({x})")
            } else {
                format!("entry '{shown}': {x}")
            }
        })?;
        if n > bound {
            return Err(format!(
                "entry '{shown}' unpacks to more than {bound} bytes (it declares {}; the limits are {MAX_ENTRY_BYTES} bytes per entry and {MAX_ARCHIVE_BYTES} bytes per FMU)",
                e.size()
            ));
        }
        total += n;
        #[cfg(unix)]
        if let Some(mode) = e.unix_mode() {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&out, std::fs::Permissions::from_mode(mode & 0o755));
        }
    }
    Ok(())
}

impl Fmu {
    /// Open an FMU file, or return the already open one for the same file
    /// (canonical path, modification time and size), as long as it is alive.
    pub fn open(path: impl AsRef<Path>) -> Result<Arc<Fmu>, FmuError> {
        Self::open_as(path, InterfaceKind::CoSimulation)
    }

    /// [`Fmu::open`] for the interface `kind`: `CoSimulation` ([`FmuBlock`]) or
    /// `ModelExchange` ([`crate::me::MeBlock`], with torsion's solver).
    pub fn open_as(path: impl AsRef<Path>, kind: InterfaceKind) -> Result<Arc<Fmu>, FmuError> {
        let path = path.as_ref();
        let read = |e: std::io::Error| FmuError::Read { path: path.to_path_buf(), why: e.to_string() };
        let canon = std::fs::canonicalize(path).map_err(read)?;
        if canon.is_dir() {
            return Err(FmuError::Read { path: path.to_path_buf(), why: "it is a folder".into() });
        }
        let meta = torsion_core::output::check_regular(&canon).map_err(read)?;
        let key = (canon.clone(), meta.modified().ok(), meta.len(), kind);
        // The process-wide lock is held only to find the file's slot; loading holds the
        // slot's own lock, so that opening one FMU waits only for an open of the same file.
        let slot = {
            let mut c = cache().lock().unwrap_or_else(|p| p.into_inner());
            c.retain(|_, s| Arc::strong_count(s) > 1 || s.try_lock().map_or(true, |w| w.strong_count() > 0));
            c.entry(key).or_default().clone()
        };
        let mut w = slot.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(f) = w.upgrade() {
            return Ok(f);
        }
        let f = Arc::new(Self::load(&canon, &OpenOptions::default(), kind)?);
        *w = Arc::downgrade(&f);
        let mut n = loads().lock().unwrap_or_else(|p| p.into_inner());
        if n.len() < COUNTED_FILES || n.contains_key(&canon) {
            *n.entry(canon).or_default() += 1;
        }
        Ok(f)
    }

    /// How many times this process has unpacked and loaded the FMU file `path` through
    /// [`Fmu::open`] / [`Fmu::open_as`] (a reopen of a live `Fmu` is no load): the first 1024
    /// files opened are counted, later ones read 0. For tests and diagnostics of the cache.
    pub fn loads_of(path: impl AsRef<Path>) -> u64 {
        let Ok(canon) = std::fs::canonicalize(path) else { return 0 };
        loads().lock().unwrap_or_else(|p| p.into_inner()).get(&canon).copied().unwrap_or(0)
    }

    /// Open an FMU file afresh (no cache) with options.
    pub fn open_with(path: impl AsRef<Path>, opt: &OpenOptions) -> Result<Arc<Fmu>, FmuError> {
        Self::open_as_with(path, InterfaceKind::CoSimulation, opt)
    }

    /// [`Fmu::open_with`] for the interface `kind` (see [`Fmu::open_as`]).
    pub fn open_as_with(path: impl AsRef<Path>, kind: InterfaceKind, opt: &OpenOptions) -> Result<Arc<Fmu>, FmuError> {
        Self::load(path.as_ref(), opt, kind).map(Arc::new)
    }

    fn load(path: &Path, opt: &OpenOptions, kind: InterfaceKind) -> Result<Fmu, FmuError> {
        let p = || path.to_path_buf();
        let Archive { mut zip, desc, spec, map, binary } = read(path, kind)?;

        let mut tb = tempfile::Builder::new();
        tb.prefix("torsion-fmu-");
        let dir = match &opt.temp_root {
            Some(root) => tb.tempdir_in(root),
            None => tb.tempdir(),
        }
        .map_err(|e| FmuError::Unpack { path: p(), why: format!("cannot create a temporary folder: {e}") })?;
        extract_bounded(&mut zip, dir.path()).map_err(|why| FmuError::Unpack { path: p(), why })?;
        let res = dir.path().join("resources");
        let _ = std::fs::create_dir_all(&res);
        let resources = match desc.version {
            FmiVersion::Fmi2 => file_uri(&res),
            FmiVersion::Fmi3 => format!("{}{}", res.display(), std::path::MAIN_SEPARATOR),
        };
        let bin_path = dir.path().join(&binary);
        let load_spec = LoadSpec {
            version: desc.version,
            can_get_and_set_state: desc.cs.can_get_and_set_state,
            can_serialize_state: desc.cs.can_serialize_state,
            path: &bin_path,
        };
        let lib = if kind == InterfaceKind::ModelExchange {
            Library::load_model_exchange(&load_spec)
        } else {
            Library::load(&load_spec)
        }
        .map_err(|e| match e {
            LoadError::Open(why) => FmuError::Load { path: p(), binary: binary.clone(), why },
            LoadError::Missing { symbol, why } => FmuError::MissingSymbol {
                path: p(),
                binary: binary.clone(),
                symbol,
                version: desc.version.label(),
                why,
            },
            LoadError::Mismatch(why) => FmuError::Load { path: p(), binary: binary.clone(), why },
        })?;
        let call_lock = Some(Mutex::new(()));
        Ok(Fmu {
            path: path.to_path_buf(),
            desc,
            spec,
            map,
            interface: kind,
            lib: Arc::new(lib),
            call_lock,
            live: Mutex::new(Vec::new()),
            resources,
            dir,
        })
    }

    /// The FMU file this was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }
    /// The private folder the archive is unpacked into (removed when the `Fmu` is dropped).
    pub fn unpacked_dir(&self) -> &Path {
        self.dir.path()
    }
    /// The interface the instances use (`CoSimulation` or `ModelExchange`).
    pub fn interface(&self) -> InterfaceKind {
        self.interface
    }
    /// The parsed model description.
    pub fn description(&self) -> &ModelDesc {
        &self.desc
    }
    /// FMI 2.0 or FMI 3.0.
    pub fn version(&self) -> FmiVersion {
        self.desc.version
    }
    /// `modelName` of the model description.
    pub fn model_name(&self) -> &str {
        &self.desc.model_name
    }
    /// The variable table as torsion sees it (the kind is `FMU <modelIdentifier>`).
    pub fn spec(&self) -> &BlockSpec {
        &self.spec
    }
    /// Where each row of [`Fmu::spec`] lives in the FMU.
    pub fn var_map(&self) -> &[VarMap] {
        &self.map
    }
    /// Variables left out of the table: (name, causality, why).
    pub fn unsupported(&self) -> &[(String, String, String)] {
        &self.desc.unsupported
    }
    /// Why `name` is not in the table (it is a variable of an unsupported type), if so.
    pub fn why_unusable(&self, name: &str) -> Option<String> {
        self.desc.unsupported.iter().find(|(n, _, _)| n == name).map(|(n, c, why)| {
            format!("FMU {}: variable '{n}' ({c}) cannot be connected or set: {why}", self.path.display())
        })
    }
    /// [`Fmu::why_unusable`] from the model description of the FMU file `path` alone (the
    /// archive is not unpacked, the binary not loaded: for an error message, e.g. about an
    /// isolated instance): `(causality, why)` of the variable `name` of an unsupported type,
    /// `None` if it has none such (or the file cannot be read).
    pub fn why_unusable_in(path: &Path, name: &str) -> Option<(String, String)> {
        let meta = torsion_core::output::check_regular(path).ok()?;
        if meta.len() > MAX_ARCHIVE_BYTES {
            return None;
        }
        let mut zip = zip::ZipArchive::new(std::fs::File::open(path).ok()?).ok()?;
        check_entries(&mut zip).ok()?;
        let entry = zip.by_name("modelDescription.xml").ok()?;
        let md = schema::read_from(entry, &schema::ReadOptions::default()).ok()?;
        let desc = model::from_schema(&md).ok()?;
        desc.unsupported.into_iter().find(|(n, _, _)| n == name).map(|(_, c, why)| (c, why))
    }
    /// Sample time the master must step this FMU with: the `DefaultExperiment`
    /// step size of an FMU that cannot handle a variable communication step.
    pub fn sample_time(&self) -> Option<f64> {
        if self.desc.cs.can_handle_variable_step {
            None
        } else {
            self.desc.step_size
        }
    }
    /// What the instances get as resource location (FMI 2: `file:` URI; FMI 3: path ending in a separator).
    pub fn resource_location(&self) -> &str {
        &self.resources
    }

    /// A new instance wrapped in a [`torsion_core::Instance`] (log to the global log).
    pub fn instantiate(self: &Arc<Self>, name: &str) -> Result<Instance, FmuError> {
        self.instantiate_with(name, &InstanceOptions::default())
    }

    /// A new instance with options.
    /// A Model Exchange FMU ([`Fmu::open_as`]) is solved with the default [`crate::me::SolverOptions`].
    pub fn instantiate_with(self: &Arc<Self>, name: &str, opt: &InstanceOptions) -> Result<Instance, FmuError> {
        if self.interface == InterfaceKind::ModelExchange {
            let b = self.me_block(name, opt, &crate::me::SolverOptions::default())?;
            return Ok(Instance::new(name, Box::new(b)));
        }
        Ok(Instance::new(name, Box::new(self.block(name, opt)?)))
    }

    /// The bare block of a new instance.
    pub fn block(self: &Arc<Self>, name: &str, opt: &InstanceOptions) -> Result<FmuBlock, FmuError> {
        let raw = self.raw_instance(name, opt)?;
        Ok(FmuBlock::new(self.clone(), name.to_string(), raw))
    }

    /// A new FMU instance (name checked, counted as live until [`Fmu::release`]).
    pub(crate) fn raw_instance(&self, name: &str, opt: &InstanceOptions) -> Result<abi::RawInstance, FmuError> {
        check_name(name)?;
        {
            let mut live = self.live.lock().unwrap_or_else(|p| p.into_inner());
            if self.desc.cs.only_once_per_process {
                if let Some(existing) = live.first() {
                    return Err(FmuError::OnlyOnce {
                        path: self.path.clone(),
                        model: self.desc.model_name.clone(),
                        existing: existing.clone(),
                        instance: name.into(),
                    });
                }
            }
            live.push(name.to_string());
        }
        let sink = opt.log.clone().unwrap_or_else(|| Arc::new(torsion_core::log::global().clone()));
        let env = Box::new(abi::LogEnv { instance: name.to_string(), sink, last: Mutex::new(String::new()) });
        let r = {
            let _g = self.call_lock.as_ref().map(|l| l.lock().unwrap_or_else(|p| p.into_inner()));
            abi::RawInstance::instantiate(
                &self.lib,
                abi::InstantiateArgs {
                    name,
                    token: &self.desc.token,
                    resources: &self.resources,
                    logging_on: opt.debug_log,
                    env,
                },
            )
        };
        match r {
            Ok(raw) => Ok(raw),
            Err((f, env)) => {
                self.release(name);
                Err(FmuError::Call {
                    instance: name.into(),
                    model: self.desc.model_name.clone(),
                    function: f.function,
                    outcome: f.outcome,
                    time: self.desc.start_time.unwrap_or(0.0),
                    last_log: env.last_message(),
                })
            }
        }
    }

    pub(crate) fn release(&self, name: &str) {
        let mut live = self.live.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(i) = live.iter().position(|n| n == name) {
            live.remove(i);
        }
    }
}

/// An instance name FMI accepts: not empty, no NUL character.
pub(crate) fn check_name(name: &str) -> Result<(), FmuError> {
    if name.trim().is_empty() {
        return Err(FmuError::BadName { name: name.into(), why: "it is empty (FMI needs a non-empty instance name)" });
    }
    if name.contains('\0') {
        return Err(FmuError::BadName { name: name.into(), why: "it contains a NUL character" });
    }
    Ok(())
}

/// What [`read`] finds in an FMU archive without unpacking or loading anything.
pub(crate) struct Archive {
    zip: zip::ZipArchive<std::fs::File>,
    pub(crate) desc: ModelDesc,
    pub(crate) spec: BlockSpec,
    map: Vec<VarMap>,
    /// The archive's entry of this machine's binary (present: checked).
    binary: String,
}

/// Open the archive (bounds checked), read and check its model description, derive torsion's
/// table for the interface `kind` and check that the binary of this machine is there.
pub(crate) fn read(path: &Path, kind: InterfaceKind) -> Result<Archive, FmuError> {
    let p = || path.to_path_buf();
    if path.is_dir() {
        return Err(FmuError::Read { path: p(), why: "it is a folder".into() });
    }
    let meta =
        torsion_core::output::check_regular(path).map_err(|e| FmuError::Read { path: p(), why: e.to_string() })?;
    if meta.len() > MAX_ARCHIVE_BYTES {
        return Err(FmuError::Read {
            path: p(),
            why: format!("it has {} bytes, more than the limit of {MAX_ARCHIVE_BYTES} bytes for an FMU", meta.len()),
        });
    }
    let file = std::fs::File::open(path).map_err(|e| FmuError::Read { path: p(), why: e.to_string() })?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| FmuError::NotZip { path: p(), why: zip_why(&e) })?;
    check_entries(&mut zip).map_err(|why| FmuError::Unpack { path: p(), why })?;
    let names: Vec<String> = zip.file_names().map(str::to_string).collect();
    let md = {
        let entry = match zip.by_name("modelDescription.xml") {
            Ok(e) => e,
            Err(_) => {
                let mut shown: Vec<&str> = names.iter().take(8).map(String::as_str).collect();
                if names.len() > 8 {
                    shown.push("…");
                }
                let entries = if shown.is_empty() { "none".to_string() } else { shown.join(", ") };
                return Err(FmuError::NoModelDescription { path: p(), entries });
            }
        };
        schema::read_from(entry, &schema::ReadOptions::default()).map_err(|e| read_error(p(), e))?
    };
    let desc = model::from_schema_as(&md, kind).map_err(|e| match e {
        ParseError::Read(e) => read_error(p(), *e),
        ParseError::Description(what) => FmuError::Description { path: p(), what },
        ParseError::ModelExchangeOnly(model) => FmuError::ModelExchangeOnly { path: p(), model },
    })?;
    drop(md);
    let id = &desc.cs.model_identifier;
    let binary = schema::platform::binary_entry(desc.version, id)
        .unwrap_or_else(|| format!("binaries/<no FMI platform folder for {}>/{id}", schema::platform::this_machine()));
    if !names.contains(&binary) {
        let mut present: Vec<&str> =
            names.iter().filter(|n| n.starts_with("binaries/") && !n.ends_with('/')).map(String::as_str).collect();
        present.truncate(8);
        let present = if present.is_empty() { "none".to_string() } else { present.join(", ") };
        return Err(FmuError::NoBinary { path: p(), expected: binary, present });
    }
    let (spec, map) = build_spec(&desc).map_err(|what| FmuError::Description { path: p(), what })?;
    Ok(Archive { zip, desc, spec, map, binary })
}

/// The importer's error for a refused model description: the version, the XML or the position and what.
fn read_error(path: PathBuf, e: schema::ReadError) -> FmuError {
    match e.kind {
        ReadErrorKind::Version { text } => FmuError::Version { path, version: text },
        ReadErrorKind::Xml { why } => FmuError::Xml { path, why },
        kind if e.line == 0 => FmuError::Description { path, what: kind.to_string() },
        kind => FmuError::DescriptionAt { path, line: e.line, column: e.column, what: kind.to_string() },
    }
}

/// `file:` URI of an absolute path (percent-encoding everything but unreserved characters and `/`).
fn file_uri(p: &Path) -> String {
    let mut s = String::from("file://");
    for b in p.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

/// The torsion table of a model description (see docs/fmi.md, "Import").
fn build_spec(d: &ModelDesc) -> Result<(BlockSpec, Vec<VarMap>), String> {
    let mut vars = Vec::new();
    let mut map = Vec::new();
    let mut fmi_of = Vec::new();
    for v in d.vars.iter().filter(|v| v.causality != FmiCausality::Independent) {
        let causality = match v.causality {
            FmiCausality::Parameter => Causality::Parameter,
            FmiCausality::Input => Causality::Input,
            FmiCausality::Output => Causality::Output,
            _ => Causality::Local,
        };
        let mut variability = match v.variability {
            FmiVariability::Constant | FmiVariability::Fixed => Variability::Fixed,
            FmiVariability::Tunable => Variability::Tunable,
            FmiVariability::Discrete => Variability::Discrete,
            FmiVariability::Continuous => Variability::Continuous,
        };
        if causality == Causality::Parameter && variability != Variability::Tunable {
            variability = Variability::Fixed;
        }
        let ty = match v.kind {
            ValueKind::F64 | ValueKind::F32 => VarType::Real,
            ValueKind::Bool => VarType::Boolean,
            _ => VarType::Integer,
        };
        let start = v.start.unwrap_or(0.0);
        let mut s = VarSpec::local(Cow::Owned(v.name.clone()), "");
        s.causality = causality;
        s.variability = variability;
        s.ty = ty;
        s.unit = Cow::Owned(v.unit.clone());
        s.start = if start.is_finite() { start } else { 0.0 };
        match (ty, crate::exact::int_bounds(v)) {
            (VarType::Boolean, _) => (s.min, s.max) = (0.0, 1.0),
            (_, Some(b)) => (s.min, s.min_open, s.max, s.max_open) = b,
            _ => {
                s.min = v.min.unwrap_or(f64::NEG_INFINITY);
                s.max = v.max.unwrap_or(f64::INFINITY);
            }
        }
        s.description = Cow::Owned(v.description.clone());
        s.has_start = causality != Causality::Input || v.start.is_some();
        // FMI 2.0.4 §4.2.4 / FMI 3.0 §2.3.2: a non-constant variable with initial="exact" or
        // "approx" may be set before initialization (outputs and locals here; parameters and
        // inputs follow their causality).
        if matches!(causality, Causality::Output | Causality::Local) && v.variability != FmiVariability::Constant {
            s.initial = match v.initial {
                Some(schema::Initial::Exact) => torsion_core::Initial::Exact,
                Some(schema::Initial::Approx) => torsion_core::Initial::Approx,
                _ => torsion_core::Initial::Calculated,
            };
        }
        vars.push(s);
        let (element, elements) = v.element.map_or((0, 1), |e| (e.index, e.count));
        let start_exact = v.start_value.as_ref().is_none_or(crate::exact::travels_exactly);
        map.push(VarMap { fmi_vr: v.vr, kind: v.kind, has_start: v.start.is_some(), start_exact, element, elements });
        fmi_of.push(v.vr);
    }
    let inputs: Vec<usize> = (0..vars.len()).filter(|&i| vars[i].causality == Causality::Input).collect();
    // FMU value reference of each input → its rows (an array input: every element; linear in the
    // number of variables and dependencies).
    let mut input_row: HashMap<u32, Vec<u32>> = HashMap::new();
    for &j in &inputs {
        input_row.entry(fmi_of[j]).or_default().push(j as u32);
    }
    for i in 0..vars.len() {
        if vars[i].causality != Causality::Output {
            continue;
        }
        let deps: Vec<u32> = match d.output_deps.get(&fmi_of[i]) {
            Some(Some(list)) => {
                let mut rows: Vec<u32> = list.iter().filter_map(|vr| input_row.get(vr)).flatten().copied().collect();
                rows.sort_unstable();
                rows.dedup();
                rows
            }
            // No dependency list, or the output is not listed: depends on every input.
            _ => inputs.iter().map(|&j| j as u32).collect(),
        };
        vars[i].depends_on = deps;
    }
    let spec = BlockSpec::from_parts(
        Cow::Owned(format!("FMU {}", d.cs.model_identifier)),
        Cow::Owned(if d.description.is_empty() { d.model_name.clone() } else { d.description.clone() }),
        vars,
        d.cs.can_handle_variable_step,
    );
    spec.validate()?;
    Ok((spec, map))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 300 000 variables (150 000 inputs, 150 000 outputs each depending on one input) become a
    /// table, right. No timing is asserted (docs/fmi.md has the figure); the duplicate-name check and
    /// the dependency mapping were quadratic, over 120 s at this size, which shows as this test's run time.
    #[test]
    fn three_hundred_thousand_variables_import_in_linear_time() {
        let n = 300_000;
        let mut x = String::from(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="big" guid="g"><CoSimulation modelIdentifier="big"/><ModelVariables>"#,
        );
        for i in 0..n {
            let c = if i % 2 == 0 { "input" } else { "output" };
            x += &format!("\n<ScalarVariable name=\"v{i}\" valueReference=\"{i}\" causality=\"{c}\"><Real start=\"0.5\"/></ScalarVariable>");
        }
        x += "</ModelVariables><ModelStructure><Outputs>";
        for i in (1..n).step_by(2) {
            x += &format!("<Unknown index=\"{}\" dependencies=\"{i}\"/>", i + 1);
        }
        x += "</Outputs></ModelStructure></fmiModelDescription>";
        let desc = model::parse(&x).unwrap();
        let (spec, map) = build_spec(&desc).unwrap();
        assert_eq!((spec.vars.len(), map.len()), (n, n));
        // Output v299999 (row 299999) depends on input v299998 (row 299998) only.
        assert_eq!(spec.vars[n - 1].depends_on, [n as u32 - 2]);
    }
}
