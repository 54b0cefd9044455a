//! [`export`]: a block kind with baked settings → an FMI 2.0 or FMI 3.0 Co-Simulation `.fmu`.
//!
//! ```text
//! KIND.fmu (zip)
//! ├── modelDescription.xml                 from the block's variable table (crate::model, crate::model3)
//! ├── binaries/linux64/KIND.so             copy of libtorsion_fmi.so (crate::binary); FMI 3.0: binaries/x86_64-linux/
//! ├── resources/torsion.json               kind, structural arguments, baked values, GUID (crate::config)
//! ├── resources/arg_<name>_<file>          files named by structural arguments (e.g. a Table's CSV)
//! └── documentation/index.html             equations and variable table (crate::doc)
//! ```
//!
//! Every FMU carries the same generic binary (it exports both function sets);
//! `fmi2Instantiate` / `fmi3InstantiateCoSimulation` read
//! `resources/torsion.json` to build its block. The settings are checked at
//! export time exactly as the binary will apply them: the block is built,
//! the values are set by name (range checks), and it is initialized once at
//! `t = 0` (consistency checks, sample time), so an FMU that exports also
//! instantiates and initializes.
#![forbid(unsafe_code)]

use crate::binary::{self, BinaryError};
use crate::config::{ArgValue, FmuConfig};
use crate::model::{model_description, ModelOptions};
use crate::model3::model_description3;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;
use torsion_blocks::{Arg, Args};
use torsion_core::output::{OutFile, Replace};
use torsion_core::{BlockSpec, Causality};
pub use torsion_fmi_schema::FmiVersion;

/// What to bake into the FMU besides the kind.
#[derive(Debug, Clone, Default)]
pub struct Settings {
    /// Parameter values and input start values by variable name, applied in
    /// order; they become the `start` values of `modelDescription.xml`.
    pub values: Vec<(String, f64)>,
    /// Structural arguments of the kind (`torsion blocks` lists them), e.g.
    /// `n` of `NMassChain`, `table` / `file` of `Table`. A text argument that
    /// names an existing file ships that file in `resources/`.
    pub args: Args,
    /// The FMU binary to pack; `None`: located by [`crate::binary::locate`].
    pub binary: Option<PathBuf>,
    /// FMI 2.0 (the default) or FMI 3.0.
    pub fmi: FmiVersion,
}

impl Settings {
    /// Nothing baked, the binary located, FMI 2.0 (= [`Settings::default`]).
    pub fn new() -> Self {
        Self::default()
    }
    /// Bake `name = value` (a parameter or an input's start value).
    pub fn set(mut self, name: impl Into<String>, value: f64) -> Self {
        self.values.push((name.into(), value));
        self
    }
    /// A structural argument.
    pub fn arg(mut self, name: impl Into<String>, value: Arg) -> Self {
        self.args.insert(name.into(), value);
        self
    }
    /// Export for this FMI version.
    pub fn fmi(mut self, version: FmiVersion) -> Self {
        self.fmi = version;
        self
    }
    /// Pack this binary instead of locating one.
    pub fn binary(mut self, path: impl Into<PathBuf>) -> Self {
        self.binary = Some(path.into());
        self
    }
}

/// Errors of [`export`]; each names the kind and what to fix.
#[derive(Debug, Error)]
pub enum ExportError {
    #[error(
        "cannot export '{kind}' as FMI {}: the standard names no binaries/ folder for this machine ({machine})",
        fmi.label()
    )]
    /// The FMI standard has no platform folder for this machine (see `torsion_fmi_schema::platform`).
    NoPlatform {
        /// The block kind.
        kind: String,
        /// The FMI version asked for.
        fmi: FmiVersion,
        /// `<os>/<arch>` of this machine.
        machine: String,
    },
    #[error("cannot export '{kind}': {source}")]
    /// The block cannot be built from the structural arguments.
    Build {
        /// The block kind.
        kind: String,
        /// The builder's error.
        source: Box<torsion_blocks::BuildError>,
    },
    #[error("cannot export '{kind}': setting {name} = {value}: {reason}")]
    /// The block refuses a baked value (e.g. an unknown variable or a value out of range).
    Setting {
        /// The block kind.
        kind: String,
        /// The variable.
        name: String,
        /// The value.
        value: f64,
        /// The block's message.
        reason: String,
    },
    #[error("cannot export '{kind}': the block does not initialize with these settings: {reason}")]
    /// The block does not initialize at `t = 0` with the settings.
    Init {
        /// The block kind.
        kind: String,
        /// The block's message.
        reason: String,
    },
    #[error(
        "cannot export '{kind}': structural argument '{arg}' names the file {path}, which cannot be read: {source}"
    )]
    /// A file named by a structural argument cannot be read.
    Resource {
        /// The block kind.
        kind: String,
        /// The argument.
        arg: String,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    #[error("cannot export '{kind}': {source}")]
    /// No valid FMU binary ([`crate::binary`]).
    Binary {
        /// The block kind.
        kind: String,
        /// Why.
        source: BinaryError,
    },
    #[error("cannot write {path}: {why}")]
    /// The `.fmu` cannot be written.
    Write {
        /// The `.fmu` path.
        path: PathBuf,
        /// What failed.
        why: String,
    },
}

/// Everything of an FMU except the binary (also used by tests to unpack an FMU by hand).
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The FMI version of the FMU.
    pub fmi: FmiVersion,
    /// The content of `resources/torsion.json`.
    pub cfg: FmuConfig,
    /// The block's variable table.
    pub spec: BlockSpec,
    /// Start values by value reference (after the baked settings).
    pub values: Vec<f64>,
    /// Sample time of a sampled block.
    pub sample_time: Option<f64>,
    /// Registry one-line summary.
    pub summary: String,
    /// Files for `resources/` besides `torsion.json`: (file name, bytes).
    pub resources: Vec<(String, Vec<u8>)>,
}

impl Prepared {
    /// `modelIdentifier` (= the kind; also the binary's file stem).
    pub fn model_identifier(&self) -> &str {
        &self.spec.kind
    }
    /// `modelDescription.xml` for [`Prepared::fmi`].
    pub fn model_description(&self) -> String {
        let opt = ModelOptions { guid: &self.cfg.guid, values: &self.values, sample_time: self.sample_time };
        match self.fmi {
            FmiVersion::Fmi2 => model_description(&self.spec, &opt),
            FmiVersion::Fmi3 => model_description3(&self.spec, &opt),
        }
    }
    /// `documentation/index.html`.
    pub fn documentation(&self) -> String {
        crate::doc::index_html(self.fmi, &self.spec, &self.summary, &self.values, &self.cfg.guid)
    }
    /// Path of the binary inside the FMU (`binaries/<platform>/<modelIdentifier>.so`; [`prepare`]
    /// refuses a machine without a platform folder, so this is `binaries/?/…` only for a `Prepared` made otherwise).
    pub fn binary_entry(&self) -> String {
        torsion_fmi_schema::platform::binary_entry(self.fmi, self.model_identifier())
            .unwrap_or_else(|| format!("binaries/?/{}", self.model_identifier()))
    }
    /// Write `resources/` (torsion.json and shipped files) into `dir`.
    pub fn write_resources(&self, dir: &Path) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        std::fs::write(dir.join("torsion.json"), self.cfg.to_json())?;
        for (name, bytes) in &self.resources {
            std::fs::write(dir.join(name), bytes)?;
        }
        Ok(())
    }
}

/// Check the settings and produce the FMU content (module docs).
pub fn prepare(kind: &str, settings: &Settings) -> Result<Prepared, ExportError> {
    let build = |source| ExportError::Build { kind: kind.to_string(), source: Box::new(source) };
    if binary::platform_of(settings.fmi).is_none() {
        return Err(ExportError::NoPlatform {
            kind: kind.to_string(),
            fmi: settings.fmi,
            machine: torsion_fmi_schema::platform::this_machine(),
        });
    }
    let info = torsion_blocks::kinds().iter().find(|k| k.kind == kind);
    let block = torsion_blocks::create(kind, &settings.args).map_err(build)?;
    let mut inst = torsion_core::Instance::new("export", block);
    for (name, value) in &settings.values {
        inst.set(name, *value).map_err(|e| ExportError::Setting {
            kind: kind.to_string(),
            name: name.clone(),
            value: *value,
            reason: e.to_string(),
        })?;
    }
    let spec = inst.spec().clone();
    let values = inst.values().to_vec();
    inst.initialize(0.0).map_err(|e| ExportError::Init { kind: kind.to_string(), reason: e.to_string() })?;
    let sample_time = inst.sample_time();

    let mut args = BTreeMap::new();
    let mut resources = Vec::new();
    for (name, a) in &settings.args {
        let v = match a {
            Arg::Num(x) => ArgValue::Num(*x),
            Arg::Table(t) => ArgValue::Table(t.clone()),
            Arg::Text(s) if Path::new(s).is_file() => {
                let path = PathBuf::from(s);
                let bytes = std::fs::read(&path).map_err(|source| ExportError::Resource {
                    kind: kind.to_string(),
                    arg: name.clone(),
                    path: path.clone(),
                    source,
                })?;
                let base = path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
                let file = format!("arg_{name}_{}", sanitize(&base));
                resources.push((file.clone(), bytes));
                ArgValue::Resource(file)
            }
            Arg::Text(s) => ArgValue::Text(s.clone()),
        };
        args.insert(name.clone(), v);
    }
    // Bake only what differs from the block's own start values, in the given order.
    let baked: Vec<(String, f64)> = spec
        .vars
        .iter()
        .enumerate()
        .filter(|(_, v)| matches!(v.causality, Causality::Parameter | Causality::Input))
        .filter(|(vr, v)| values[*vr].to_bits() != v.start.to_bits())
        .map(|(vr, v)| (v.name.to_string(), values[vr]))
        .collect();
    let cfg = FmuConfig::new(kind, args, baked);
    Ok(Prepared {
        fmi: settings.fmi,
        cfg,
        spec,
        values,
        sample_time,
        summary: info.map(|i| i.summary.to_string()).unwrap_or_default(),
        resources,
    })
}

fn sanitize(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') { c } else { '_' }).collect()
}

/// The result of [`export`].
#[derive(Debug, Clone)]
pub struct Exported {
    /// The FMI version of the FMU.
    pub fmi: FmiVersion,
    /// The `.fmu` written.
    pub path: PathBuf,
    /// The block kind.
    pub kind: String,
    /// `modelIdentifier` (= the kind; the binary's file stem).
    pub model_identifier: String,
    /// FMI 2.0 `guid` / FMI 3.0 `instantiationToken` ([`FmuConfig::guid`]).
    pub guid: String,
    /// The binary that was packed (after the checks of [`crate::binary`]).
    pub binary: PathBuf,
    /// Sample time of a sampled block (the `DefaultExperiment` step size).
    pub sample_time: Option<f64>,
    /// Zip entry names, in order.
    pub entries: Vec<String>,
}

/// Export `kind` with `settings` as an FMI 2.0 or 3.0 ([`Settings::fmi`]) Co-Simulation FMU at `out_path`
/// (parent folders are created; the file is written through [`torsion_core::output::OutFile`]:
/// an existing file is replaced, atomically, only when torsion wrote it — an FMU or SSP with
/// torsion's archive comment, or a file its folder's manifest lists).
pub fn export(kind: &str, settings: &Settings, out_path: &Path) -> Result<Exported, ExportError> {
    let p = prepare(kind, settings)?;
    let bin = binary::locate(settings.binary.as_deref())
        .map_err(|source| ExportError::Binary { kind: kind.to_string(), source })?;
    let so = std::fs::read(&bin).map_err(|e| ExportError::Binary {
        kind: kind.to_string(),
        source: BinaryError::Read { path: bin.clone(), source: e },
    })?;
    let id = p.model_identifier().to_string();
    let mut files: Vec<(String, Vec<u8>, bool)> = vec![
        ("modelDescription.xml".into(), p.model_description().into_bytes(), false),
        (p.binary_entry(), so, true),
        ("resources/torsion.json".into(), p.cfg.to_json().into_bytes(), false),
    ];
    for (name, bytes) in &p.resources {
        files.push((format!("resources/{name}"), bytes.clone(), false));
    }
    files.push(("documentation/index.html".into(), p.documentation().into_bytes(), false));

    let werr = |why: String| ExportError::Write { path: out_path.to_path_buf(), why };
    if out_path.is_dir() {
        return Err(werr("it is a folder; give the .fmu file to write".into()));
    }
    let mut out = OutFile::create(out_path, Replace::ListedOrArchive).map_err(|e| werr(e.to_string()))?;
    let entries = write_zip(&mut out, &files).map_err(werr)?;
    out.commit().map_err(|e| werr(e.to_string()))?;
    Ok(Exported {
        fmi: p.fmi,
        path: out_path.to_path_buf(),
        kind: kind.to_string(),
        model_identifier: id,
        guid: p.cfg.guid.clone(),
        binary: bin,
        sample_time: p.sample_time,
        entries,
    })
}

/// The bytes of entry `name` of the FMU (zip) at `fmu`.
pub fn read_entry(fmu: &Path, name: &str) -> Result<Vec<u8>, String> {
    let f = std::fs::File::open(fmu).map_err(|e| format!("cannot open {}: {e}", fmu.display()))?;
    let mut z = zip::ZipArchive::new(f).map_err(|e| format!("{} is not a zip file: {e}", fmu.display()))?;
    let mut e = z.by_name(name).map_err(|e| format!("{} has no entry '{name}': {e}", fmu.display()))?;
    let mut out = Vec::new();
    std::io::Read::read_to_end(&mut e, &mut out)
        .map_err(|e| format!("cannot read '{name}' of {}: {e}", fmu.display()))?;
    Ok(out)
}

/// Uncompressed size and CRC-32 of entry `name` of the FMU at `fmu` (from the zip directory, no unpacking).
pub fn entry_info(fmu: &Path, name: &str) -> Result<(u64, u32), String> {
    let f = std::fs::File::open(fmu).map_err(|e| format!("cannot open {}: {e}", fmu.display()))?;
    let mut z = zip::ZipArchive::new(f).map_err(|e| format!("{} is not a zip file: {e}", fmu.display()))?;
    let e = z.by_name(name).map_err(|e| format!("{} has no entry '{name}': {e}", fmu.display()))?;
    Ok((e.size(), e.crc32()))
}

fn write_zip(out: &mut OutFile, files: &[(String, Vec<u8>, bool)]) -> Result<Vec<String>, String> {
    use zip::write::SimpleFileOptions;
    use zip::CompressionMethod;
    let mut z = zip::ZipWriter::new(out);
    z.set_comment(torsion_core::output::ARCHIVE_COMMENT);
    let mut names = Vec::new();
    for (name, bytes, exe) in files {
        // The binary is large and compresses slowly: fastest deflate level for it.
        let opt = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .compression_level(Some(if *exe { 1 } else { 6 }))
            .unix_permissions(if *exe { 0o755 } else { 0o644 });
        z.start_file(name.as_str(), opt).map_err(|e| e.to_string())?;
        z.write_all(bytes).map_err(|e| e.to_string())?;
        names.push(name.clone());
    }
    let w = z.finish().map_err(|e| e.to_string())?;
    w.flush().map_err(|e| e.to_string())?;
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_are_checked_and_baked_as_start_values() {
        let p = prepare("TwoMass", &Settings::new().set("Ks", 2.4504).set("Jm", 1e-3)).unwrap();
        assert_eq!(p.cfg.values, vec![("Jm".to_string(), 1e-3), ("Ks".to_string(), 2.4504)]);
        let xml = p.model_description();
        assert!(xml.contains(r#"name="Ks" valueReference="2""#), "{xml}");
        assert!(xml.contains(r#"start="2.4504""#));
        assert!(xml.contains(&p.cfg.guid));
        assert!(p.documentation().contains("Ks"));

        let e = prepare("TwoMass", &Settings::new().set("Jm", -1.0)).unwrap_err().to_string();
        assert!(e.contains("TwoMass") && e.contains("Jm") && e.contains("-1"), "{e}");
        let e = prepare("TwoMass", &Settings::new().set("nope", 1.0)).unwrap_err().to_string();
        assert!(e.contains("nope") && e.contains("Ks"), "{e}");
        let e = prepare("NoSuchKind", &Settings::new()).unwrap_err().to_string();
        assert!(e.contains("NoSuchKind") && e.contains("TwoMass"), "{e}");
        let e = prepare("TwoMass", &Settings::new().set("w_m", 1.0)).unwrap_err().to_string();
        assert!(e.contains("w_m"), "{e}");
    }

    #[test]
    fn a_sampled_kind_gets_its_sample_time_as_default_step() {
        let p = prepare("Encoder", &Settings::new().set("Ts", 2e-3)).unwrap();
        assert_eq!(p.sample_time, Some(2e-3));
        let xml = p.model_description();
        assert!(xml.contains(r#"<DefaultExperiment startTime="0.0" stepSize="0.002"/>"#), "{xml}");
        assert!(!xml.contains("canHandleVariableCommunicationStepSize"));
    }

    #[test]
    fn a_table_file_ships_as_a_resource() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("my table.csv");
        std::fs::write(&csv, "t,y\n0,1\n1,3\n").unwrap();
        let s = Settings::new().arg("file", Arg::Text(csv.to_string_lossy().into_owned()));
        let p = prepare("Table", &s).unwrap();
        assert_eq!(p.resources.len(), 1);
        assert_eq!(p.resources[0].0, "arg_file_my_table.csv");
        assert_eq!(p.cfg.args["file"], ArgValue::Resource("arg_file_my_table.csv".into()));
        let res = dir.path().join("unpacked/resources");
        p.write_resources(&res).unwrap();
        let mut inst = p.cfg.instance("t", Some(&res)).unwrap();
        inst.initialize(0.5).unwrap();
        assert_eq!(inst.get("y").unwrap(), 2.0); // halfway between (0, 1) and (1, 3)
    }
}
