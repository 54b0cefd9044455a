//! [`export`]: a [`SystemDesc`] → a `.ssp` (docs/ssp.md has the mapping).

use crate::error::Error;
use crate::fmu::{fmu_variables, FmuVar};
use crate::ssd::{Binding, Component, Connector, Experiment, Ssd};
use crate::units::base_units;
use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::{Path, PathBuf};
use torsion_core::{Causality, VarType};
use torsion_master::{Coupling, Kind, SystemDesc};

/// Options of [`export`].
#[derive(Debug, Clone, Default)]
pub struct ExportOptions {
    /// The FMU binary to pack (see `torsion_fmi::Settings::binary`); `None`: located.
    pub binary: Option<PathBuf>,
    /// `stopTime` of the default experiment; `None`: the description's `stop_time`.
    pub stop_time: Option<f64>,
}

/// What [`export`] wrote.
#[derive(Debug, Clone)]
pub struct Exported {
    /// The `.ssp` written.
    pub path: PathBuf,
    /// Zip entries in order (`SystemStructure.ssd`, then `resources/*.fmu`).
    pub entries: Vec<String>,
    /// The SSD text.
    pub ssd: String,
}

/// An FMU of the archive: its entry name and where its bytes come from.
struct FmuFile {
    entry: String,
    bytes: Vec<u8>,
}

/// The variables of instance `i` as (name, causality, type, unit) and, for a torsion
/// block, its (kind, args) key.
fn variables(desc: &SystemDesc, i: usize, file: &str) -> Result<Vec<FmuVar>, Error> {
    let d = &desc.instances[i];
    match &d.kind {
        Kind::Block(kind) => {
            let b = torsion_blocks::create(kind, &d.args)
                .map_err(|e| Error::at(file, format!("instances[{i}] ('{}')", d.name), e.to_string()))?;
            Ok(FmuVar::of_block(b.spec()))
        }
        Kind::Fmu(path) => {
            let full = desc.resolve_file(path);
            let bytes =
                torsion_core::output::read_bounded(&full, torsion_core::output::MAX_ARCHIVE_BYTES).map_err(|e| {
                    Error::Io {
                        file: full.display().to_string(),
                        msg: format!("instances[{i}] ('{}'): cannot read the FMU: {e}", d.name),
                    }
                })?;
            fmu_variables(&bytes, &full.display().to_string())
        }
    }
}

/// The SSD of `desc` and the FMUs it needs (without writing anything but the FMUs'
/// scratch files into `scratch`).
fn build(desc: &SystemDesc, opts: &ExportOptions, file: &str, scratch: &Path) -> Result<(Ssd, Vec<FmuFile>), Error> {
    let master = |e: torsion_master::Error| Error::Master { file: file.to_string(), source: Box::new(e) };
    // The rates: from the built system when every instance is a block (derived from sample times).
    let all_blocks = desc.instances.iter().all(|d| matches!(d.kind, Kind::Block(_)));
    let rates: Vec<u32> = if all_blocks {
        let sys = desc.build().map_err(master)?;
        desc.instances.iter().map(|d| sys.rate(&d.name).unwrap_or(1)).collect()
    } else {
        desc.instances.iter().map(|d| d.rate.unwrap_or(1)).collect()
    };
    let mut fmus: Vec<FmuFile> = Vec::new();
    let mut by_key: BTreeMap<String, String> = BTreeMap::new();
    let mut per_kind: BTreeMap<String, usize> = BTreeMap::new();
    let mut units: BTreeMap<String, Vec<(String, i32)>> = BTreeMap::new();
    let mut components = Vec::new();
    for (i, d) in desc.instances.iter().enumerate() {
        let vars = variables(desc, i, file)?;
        let source = match &d.kind {
            Kind::Block(kind) => {
                let key = format!("{kind} {}", serde_json::to_string(&d.args).unwrap_or_default());
                match by_key.get(&key) {
                    Some(s) => s.clone(),
                    None => {
                        let n = per_kind.entry(kind.clone()).or_insert(0);
                        *n += 1;
                        let stem = if *n == 1 { kind.clone() } else { format!("{kind}_{n}") };
                        let entry = format!("resources/{stem}.fmu");
                        // a file argument (Table's `file`) resolves like every reference of the description
                        let mut args = d.args.clone();
                        if let Some(torsion_blocks::Arg::Text(p)) = args.get_mut(torsion_master::desc::FILE_ARG) {
                            *p = desc.resolve_file(p).to_string_lossy().into_owned();
                        }
                        let mut settings = torsion_fmi::Settings { args, ..Default::default() };
                        settings.binary = opts.binary.clone();
                        let tmp = scratch.join(format!("{stem}.fmu"));
                        torsion_fmi::export(kind, &settings, &tmp).map_err(|e| Error::Fmu {
                            file: file.to_string(),
                            component: d.name.clone(),
                            source: Box::new(e),
                        })?;
                        let bytes = std::fs::read(&tmp)
                            .map_err(|e| Error::Io { file: tmp.display().to_string(), msg: e.to_string() })?;
                        fmus.push(FmuFile { entry: entry.clone(), bytes });
                        by_key.insert(key, entry.clone());
                        entry
                    }
                }
            }
            Kind::Fmu(path) => {
                let full = desc.resolve_file(path);
                let name = Path::new(path).file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
                let bytes = torsion_core::output::read_bounded(&full, torsion_core::output::MAX_ARCHIVE_BYTES)
                    .map_err(|e| Error::Io { file: full.display().to_string(), msg: e.to_string() })?;
                // the FMU under its own file name; another FMU of the same name gets `_2`, `_3`, …
                let (stem, ext) = name.rsplit_once('.').unwrap_or((&name, "fmu"));
                let mut n = 1;
                loop {
                    let entry =
                        if n == 1 { format!("resources/{name}") } else { format!("resources/{stem}_{n}.{ext}") };
                    match fmus.iter().find(|f| f.entry == entry) {
                        Some(f) if f.bytes == bytes => break entry,
                        Some(_) => n += 1,
                        None => {
                            fmus.push(FmuFile { entry: entry.clone(), bytes });
                            break entry;
                        }
                    }
                }
            }
        };
        let mut connectors = Vec::new();
        for v in &vars {
            let kind = match v.causality {
                Causality::Input => "input",
                Causality::Output => "output",
                _ => continue,
            };
            let unit = match (&v.unit, v.ty) {
                (Some(u), VarType::Real) => base_units(u).map(|b| {
                    units.insert(u.clone(), b.iter().map(|(n, e)| (n.to_string(), *e)).collect());
                    u.clone()
                }),
                _ => None,
            };
            connectors.push(Connector { name: v.name.clone(), kind: kind.into(), ty: v.ty, unit });
        }
        let mut bindings = Vec::new();
        let var_of: HashMap<&str, &_> = vars.iter().rev().map(|v| (v.name.as_str(), v)).collect();
        for (name, value) in d.params.iter() {
            let v = var_of.get(name).ok_or_else(|| {
                Error::at(
                    file,
                    format!("instances[{i}].params.{name}"),
                    format!("'{}' has no variable '{name}'", d.name),
                )
            })?;
            bindings.push(Binding { name: name.to_string(), ty: v.ty, value, unit: None });
        }
        let m = rates[i];
        components.push(Component {
            name: d.name.clone(),
            source,
            connectors,
            bindings,
            step: (m > 1).then_some(m as f64 * desc.base_step),
            interface: d.interface.text(),
        });
    }
    let mut connections = Vec::new();
    for (j, c) in desc.connections.iter().enumerate() {
        let split = |p: &str| -> Result<(String, String), Error> {
            p.split_once('.')
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .ok_or_else(|| Error::at(file, format!("connections[{j}]"), format!("'{p}' is not instance.variable")))
        };
        let (a, b) = split(&c.from)?;
        let (cc, dd) = split(&c.to)?;
        connections.push((a, b, cc, dd));
    }
    let experiment = Experiment {
        title: desc.title.clone(),
        coupling: match desc.coupling {
            Coupling::GaussSeidel => "gauss_seidel".into(),
            Coupling::Jacobi => "jacobi".into(),
        },
        every: desc.recording.every,
        records: desc.recording.vars.iter().map(|r| (r.path.clone(), r.alias.clone())).collect(),
        changes: desc.changes.iter().map(|c| (c.t, c.path.clone(), c.value)).collect(),
        rates: desc.instances.iter().filter_map(|d| d.rate.map(|m| (d.name.clone(), m))).collect(),
    };
    let ssd = Ssd {
        name: desc.title.clone().unwrap_or_else(|| "torsion".into()),
        system: "system".into(),
        components,
        connections,
        units: units.into_iter().collect(),
        start_time: desc.start_time,
        stop_time: opts.stop_time.or(desc.stop_time),
        base_step: desc.base_step,
        experiment: Some(experiment),
    };
    Ok((ssd, fmus))
}

/// The canonical SSD text of `desc` (FMUs are exported into a scratch folder and dropped).
pub fn ssd_text(desc: &SystemDesc, opts: &ExportOptions) -> Result<String, Error> {
    let scratch = scratch_dir()?;
    let r = build(desc, opts, "(description)", &scratch).map(|(s, _)| s.to_xml());
    let _ = std::fs::remove_dir_all(&scratch);
    r
}

fn scratch_dir() -> Result<PathBuf, Error> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    let d =
        std::env::temp_dir().join(format!("torsion-ssp-{}-{}", std::process::id(), N.fetch_add(1, Ordering::Relaxed)));
    std::fs::create_dir_all(&d).map_err(|e| Error::Io { file: d.display().to_string(), msg: e.to_string() })?;
    Ok(d)
}

/// Export `desc` as an SSP archive at `out` (parent folders created, replaced atomically):
/// `SystemStructure.ssd` and one FMU per distinct kind + structural arguments under
/// `resources/`.
pub fn export(desc: &SystemDesc, out: &Path, opts: &ExportOptions) -> Result<Exported, Error> {
    let file = out.display().to_string();
    if let Some(t) = opts.stop_time {
        if !(t.is_finite() && t > desc.start_time) {
            return Err(Error::Io {
                file,
                msg: format!(
                    "stop time {} s: must be finite and after the start time {} s (the SSP's DefaultExperiment stopTime)",
                    torsion_core::Num(t),
                    torsion_core::Num(desc.start_time)
                ),
            });
        }
    }
    let scratch = scratch_dir()?;
    let built = build(desc, opts, &file, &scratch);
    let _ = std::fs::remove_dir_all(&scratch);
    let (ssd, fmus) = built?;
    let text = ssd.to_xml();
    let io = |msg: String| Error::Io { file: file.clone(), msg };
    if out.is_dir() {
        return Err(io(format!(
            "{} is a folder; give the .ssp file to write (e.g. {})",
            out.display(),
            out.join("system.ssp").display()
        )));
    }
    use torsion_core::output::{OutFile, Replace};
    let mut f = OutFile::create(out, Replace::ListedOrArchive).map_err(|e| io(e.to_string()))?;
    let write = |f: &mut OutFile| -> Result<Vec<String>, String> {
        use zip::write::SimpleFileOptions;
        use zip::CompressionMethod;
        let mut z = zip::ZipWriter::new(f);
        z.set_comment(torsion_core::output::ARCHIVE_COMMENT);
        let mut names = vec!["SystemStructure.ssd".to_string()];
        let opt = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated).unix_permissions(0o644);
        z.start_file("SystemStructure.ssd", opt).map_err(|e| e.to_string())?;
        z.write_all(text.as_bytes()).map_err(|e| e.to_string())?;
        // FMUs are zips already: stored.
        let stored = SimpleFileOptions::default().compression_method(CompressionMethod::Stored).unix_permissions(0o644);
        for f in &fmus {
            z.start_file(f.entry.as_str(), stored).map_err(|e| e.to_string())?;
            z.write_all(&f.bytes).map_err(|e| e.to_string())?;
            names.push(f.entry.clone());
        }
        let w = z.finish().map_err(|e| e.to_string())?;
        w.flush().map_err(|e| e.to_string())?;
        Ok(names)
    };
    let entries = write(&mut f).map_err(|e| io(format!("cannot write: {e}")))?;
    f.commit().map_err(|e| io(e.to_string()))?;
    Ok(Exported { path: out.to_path_buf(), entries, ssd: text })
}
