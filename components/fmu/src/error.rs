//! [`FmuError`]: everything that can go wrong opening, instantiating or running an
//! FMU. Every variant names the FMU file (or the instance), the function or the
//! element concerned, and what was found.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use thiserror::Error;

/// An error of the FMU importer.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FmuError {
    /// An isolated instance (`crate::isolate`): its host cannot be started, or it
    /// failed or died while opening and instantiating the FMU.
    #[error("FMU {path}: isolated instance: {why}")]
    Host {
        /// The FMU file.
        path: PathBuf,
        /// What failed.
        why: String,
    },
    /// The file cannot be read.
    #[error("FMU {path}: cannot read the file: {why}")]
    Read {
        /// The FMU file.
        path: PathBuf,
        /// The I/O error.
        why: String,
    },
    /// The file is not a zip archive (or a damaged one).
    #[error("FMU {path}: not an FMU (an FMU is a zip archive): {why}")]
    NotZip {
        /// The FMU file.
        path: PathBuf,
        /// The zip reader's error.
        why: String,
    },
    /// The archive has no `modelDescription.xml` at its root.
    #[error("FMU {path}: the archive has no modelDescription.xml at its root (entries: {entries})")]
    NoModelDescription {
        /// The FMU file.
        path: PathBuf,
        /// The first 8 entries of the archive (`…` if more), or `none`.
        entries: String,
    },
    /// The archive cannot be unpacked into the temporary folder.
    #[error("FMU {path}: cannot unpack the archive into a temporary folder: {why}")]
    Unpack {
        /// The FMU file.
        path: PathBuf,
        /// What failed.
        why: String,
    },
    /// `modelDescription.xml` is not well-formed XML.
    #[error("FMU {path}: modelDescription.xml is not well-formed XML: {why}")]
    Xml {
        /// The FMU file.
        path: PathBuf,
        /// The XML parser's error.
        why: String,
    },
    /// `modelDescription.xml` is well-formed but not a usable model description.
    #[error("FMU {path}: modelDescription.xml: {what}")]
    Description {
        /// The FMU file.
        path: PathBuf,
        /// What is wrong, naming the element or variable.
        what: String,
    },
    /// `modelDescription.xml` is refused at a position: a value, a reference, an attribute.
    #[error("FMU {path}: modelDescription.xml:{line}:{column}: {what}")]
    DescriptionAt {
        /// The FMU file.
        path: PathBuf,
        /// Line (1-based).
        line: u32,
        /// Column (1-based).
        column: u32,
        /// What is wrong, naming the element, variable, attribute, value and what is allowed.
        what: String,
    },
    /// The FMI version is not 2.0 or 3.0.
    #[error(
        "FMU {path}: fmiVersion=\"{version}\" is not supported; torsion imports FMI 2.0 and FMI 3.0 Co-Simulation FMUs"
    )]
    Version {
        /// The FMU file.
        path: PathBuf,
        /// The `fmiVersion` attribute.
        version: String,
    },
    /// The FMU has no Co-Simulation interface.
    #[error(
        "FMU {path}: model '{model}' is a Model Exchange FMU only (no <CoSimulation> element): open it for \
         Model Exchange (interface \"model-exchange\", torsion's solver)"
    )]
    ModelExchangeOnly {
        /// The FMU file.
        path: PathBuf,
        /// The `modelName`.
        model: String,
    },
    /// The archive has no binary for this platform.
    #[error("FMU {path}: no binary for this platform: {expected} is not in the archive (binaries present: {present})")]
    NoBinary {
        /// The FMU file.
        path: PathBuf,
        /// The archive entry looked for.
        expected: String,
        /// The binaries the archive has (at most 8), or `none`.
        present: String,
    },
    /// The binary cannot be loaded.
    #[error("FMU {path}: cannot load the binary {binary}: {why}")]
    Load {
        /// The FMU file.
        path: PathBuf,
        /// The binary's entry in the archive.
        binary: String,
        /// The loader's error, or the version or platform the binary reports.
        why: String,
    },
    /// The binary does not export a function the importer needs.
    #[error("FMU {path}: the binary {binary} does not export the function {symbol}, which FMI {version} Co-Simulation requires{why}")]
    MissingSymbol {
        /// The FMU file.
        path: PathBuf,
        /// The binary's entry in the archive.
        binary: String,
        /// The missing function.
        symbol: String,
        /// `"2.0"` or `"3.0"`.
        version: &'static str,
        /// Why it is needed beyond the base set (the capability flag that asks for it), or empty.
        why: &'static str,
    },
    /// A second instance of an FMU that can be instantiated only once per process.
    #[error(
        "FMU {path}: model '{model}' declares canBeInstantiatedOnlyOncePerProcess=\"true\" and instance '{existing}' \
         is alive; cannot instantiate '{instance}'"
    )]
    OnlyOnce {
        /// The FMU file.
        path: PathBuf,
        /// The `modelName`.
        model: String,
        /// The live instance.
        existing: String,
        /// The refused instance.
        instance: String,
    },
    /// A function of the FMU failed (status Discard, Error or Fatal, or a NULL instance).
    #[error("instance '{instance}' (FMU {model}): {function} {outcome} at t = {time} s; last log message: {last_log}")]
    Call {
        /// The instance name.
        instance: String,
        /// The `modelName`.
        model: String,
        /// The FMI function.
        function: &'static str,
        /// What it returned (`returned Error`, `returned NULL`, ...).
        outcome: String,
        /// Simulation time of the call, s.
        time: f64,
        /// The last message the FMU logged for the instance, or `(none)`.
        last_log: String,
    },
    /// A request the importer refuses (variable not usable, step the FMU cannot take, …).
    #[error("instance '{instance}' (FMU {model}): {what}")]
    Refused {
        /// The instance name.
        instance: String,
        /// The `modelName`.
        model: String,
        /// What was refused and why.
        what: String,
    },
    /// An instance name that cannot be passed to C.
    #[error("instance name {name:?} is not usable: {why}")]
    BadName {
        /// The name.
        name: String,
        /// Why (empty, or contains NUL).
        why: &'static str,
    },
}
