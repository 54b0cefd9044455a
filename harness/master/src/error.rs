//! Errors of the master: every variant carries the facts needed to fix the
//! problem (instance and variable names, values, what is allowed).

use thiserror::Error;
use torsion_core::{Causality, Num, Phase, VarType};

/// An error of system construction, stepping, observing or manipulating.
#[derive(Debug, Error)]
pub enum Error {
    /// An instance name that cannot be used in `instance.variable` paths.
    #[error("instance name '{name}' is not allowed: {why}")]
    BadInstanceName {
        /// The refused name.
        name: String,
        /// What is wrong with it, e.g. "it contains whitespace".
        why: &'static str,
    },
    /// Two instances with the same name.
    #[error("an instance named '{name}' was already added")]
    DuplicateInstance {
        /// The name given twice.
        name: String,
    },
    /// An instance given to the builder that is no longer freshly instantiated.
    #[error("instance '{name}' is in phase {phase:?}; the builder needs freshly instantiated instances")]
    NotInstantiated {
        /// Name of the instance.
        name: String,
        /// The phase it is in instead of `Instantiated`.
        phase: Phase,
    },
    /// A path without the `instance.variable` shape.
    #[error("'{path}' is not a variable path: expected 'instance.variable'")]
    BadPath {
        /// The path as given.
        path: String,
    },
    /// No instance of that name.
    #[error("no instance named '{name}'; known instances: {known}")]
    UnknownInstance {
        /// The instance name asked for.
        name: String,
        /// The names of the system's instances, comma-separated, or `(none)`.
        known: String,
    },
    /// The instance has no variable of that name.
    #[error("instance '{instance}' ({kind}) has no variable '{name}'; its variables: {known}")]
    UnknownVariable {
        /// Name of the instance.
        instance: String,
        /// Its block kind, e.g. `PI`.
        kind: String,
        /// The variable name asked for.
        name: String,
        /// The instance's variable names, comma-separated.
        known: String,
    },
    /// A name `a[i]` of an element the array `a` does not have (index out of range).
    #[error("instance '{instance}' ({kind}) has no variable '{name}': the index is out of range; {range}")]
    NoElement {
        /// Name of the instance.
        instance: String,
        /// Its block kind.
        kind: String,
        /// The name asked for.
        name: String,
        /// The array and its elements, e.g. `'a' has 3 elements, a[1] … a[3]`.
        range: String,
    },
    /// The source of a connection is not an output.
    #[error("cannot connect from '{path}': it has causality {causality:?}; a connection starts at an output")]
    NotAnOutput {
        /// `instance.variable` path of the source.
        path: String,
        /// Its causality.
        causality: Causality,
    },
    /// The destination of a connection is not an input.
    #[error("cannot connect to '{path}': it has causality {causality:?}; a connection ends at an input")]
    NotAnInput {
        /// `instance.variable` path of the destination.
        path: String,
        /// Its causality.
        causality: Causality,
    },
    /// Source and destination types differ (only Integer → Real is allowed besides equal types).
    #[error(
        "cannot connect '{src}' ({src_ty:?}) to '{dst}' ({dst_ty:?}): allowed are equal types and Integer to Real"
    )]
    TypeMismatch {
        /// `instance.variable` path of the source output.
        src: String,
        /// Type of the source.
        src_ty: VarType,
        /// `instance.variable` path of the destination input.
        dst: String,
        /// Type of the destination.
        dst_ty: VarType,
    },
    /// An input with two connections.
    #[error("input '{input}' is driven twice: by '{first}' and by '{second}'")]
    DrivenTwice {
        /// `instance.variable` path of the input.
        input: String,
        /// Source of the connection made first.
        first: String,
        /// Source of the refused second connection.
        second: String,
    },
    /// Inputs without a meaningful start value (`VarSpec::no_start`) left unconnected.
    #[error("input(s) without a start value must be connected: {}", .inputs.join(", "))]
    Unconnected {
        /// `instance.variable` paths of the unconnected inputs.
        inputs: Vec<String>,
    },
    /// Base step not finite and positive.
    #[error("base step must be a finite number > 0 s, got {h}")]
    BadBaseStep {
        /// The base step given, s.
        h: f64,
    },
    /// Start time not finite.
    #[error("start time must be finite, got {t0}")]
    BadStartTime {
        /// The start time given, s.
        t0: f64,
    },
    /// A cycle of direct-feedthrough dependencies (Gauss–Seidel cannot order it).
    #[error(
        "algebraic loop through {} -> {}: {path}; every output on the loop depends directly on the input before it \
         (break it with a block without feedthrough, or use Coupling::Jacobi)",
        .instances.join(" -> "), .instances.first().map(String::as_str).unwrap_or("?")
    )]
    AlgebraicLoop {
        /// Instance names in loop order (the first is not repeated at the end).
        instances: Vec<String>,
        /// The variable-level loop: `a.y -> b.u, b.z -> a.v`.
        path: String,
    },
    /// A step multiple of 0.
    #[error("rate of '{instance}': the step multiple must be >= 1, got {multiple}")]
    BadRate {
        /// Name of the instance.
        instance: String,
        /// The step multiple given.
        multiple: u32,
    },
    /// A sampled block whose given rate does not match its sample time.
    #[error(
        "sampled instance '{instance}' has sample time {ts} s, but its rate {multiple} x base step {base} s = {} s",
        *.multiple as f64 * .base
    )]
    RateMismatch {
        /// Name of the instance.
        instance: String,
        /// The step multiple given to [`crate::SystemBuilder::rate`].
        multiple: u32,
        /// Base step of the system, s.
        base: f64,
        /// Sample time of the block, s.
        ts: f64,
    },
    /// A sampled block whose sample time is not an integer multiple of the base step.
    #[error("sampled instance '{instance}': sample time {ts} s is not an integer multiple of the base step {base} s")]
    SampleTimeNotMultiple {
        /// Name of the instance.
        instance: String,
        /// Sample time of the block, s.
        ts: f64,
        /// Base step of the system, s.
        base: f64,
    },
    /// An output or local became NaN or infinite; the run stops. Found where
    /// the value leaves its instance (a connection, a recorder row) or by the
    /// sweep at the end of a run call.
    #[error(
        "non-finite value: instance '{instance}' ({kind}) {var} = {value} at t = {time} s \
         (after {during} at base step {step})"
    )]
    NonFinite {
        /// Name of the instance the value belongs to.
        instance: String,
        /// Its block kind.
        kind: String,
        /// Name of the variable.
        var: String,
        /// The value: NaN, `inf` or `-inf`.
        value: f64,
        /// Time the value was found at (`t_k`; after `do_step` from `t_{k−m}` it is the step's end).
        time: f64,
        /// Base step count of the call that made it (`k` for evaluate, `k − m` for
        /// do_step), or the step count at the end-of-run check.
        step: u64,
        /// `"initialization"`, `"evaluate"`, `"do_step"` or `"the end-of-run check"`.
        during: &'static str,
    },
    /// A time that is not `t0 + k·h` for an integer `k` (within 1e-9 relative).
    #[error("{what} t = {t} s is not on the time grid t0 + k*h (t0 = {t0} s, h = {h} s)")]
    OffGrid {
        /// Which time, e.g. `"end time"`, `"scheduled set time"`.
        what: &'static str,
        /// The time given, s.
        t: f64,
        /// Start time of the system, s.
        t0: f64,
        /// Base step of the system, s.
        h: f64,
    },
    /// A time so far from `t0` that its step count `k = (t − t0)/h` is past what the master
    /// counts exactly ([`MAX_GRID_STEPS`](crate::MAX_GRID_STEPS)).
    #[error("{what} t = {} s is {} base steps of h = {} s from t0 = {} s, more than the {max} steps the master can count", Num(*t), Num(*steps), Num(*h), Num(*t0))]
    TooManySteps {
        /// Which time, e.g. `"end time"`.
        what: &'static str,
        /// The time given, s.
        t: f64,
        /// Start time of the system, s.
        t0: f64,
        /// Base step of the system, s.
        h: f64,
        /// `(t − t0)/h`.
        steps: f64,
        /// The bound.
        max: u64,
    },
    /// A time before the current time (or before `t0`).
    #[error("{what} t = {t} s is before the current time {now} s")]
    InThePast {
        /// Which time, e.g. `"end time"`, `"scheduled set step"`.
        what: &'static str,
        /// The time given, s.
        t: f64,
        /// The current time of the system (or `t0`), s.
        now: f64,
    },
    /// A set of an input that a connection overwrites at every communication point.
    #[error("input '{input}' is connected from '{from}'; a value set on it would be overwritten")]
    ConnectedInput {
        /// `instance.variable` path of the input.
        input: String,
        /// `instance.variable` path of the output driving it.
        from: String,
    },
    /// A previous error stopped the system.
    #[error("the system stopped at base step {step} after an error: {cause}; restore a snapshot to continue")]
    Failed {
        /// Base step count at which the system failed.
        step: u64,
        /// Text of the error that stopped it.
        cause: String,
    },
    /// The system was terminated.
    #[error("the system was terminated")]
    Terminated,
    /// A call after an instance ended the simulation ([`crate::RunResult::ended`]).
    #[error("the simulation was ended by instance '{instance}' at t = {} s (base step {step}); restore a snapshot to continue", Num(*.time))]
    Ended {
        /// The instance that ended it.
        instance: String,
        /// The communication point the run ended at (s).
        time: f64,
        /// Its base step count.
        step: u64,
    },
    /// A variable the instance has but cannot exchange (an FMU's String, Binary, Clock or
    /// array variable): the reason, instead of "no variable".
    #[error("instance '{instance}' ({kind}): variable '{name}' cannot be set, connected or recorded: {why}")]
    Unusable {
        /// Name of the instance.
        instance: String,
        /// Its block kind.
        kind: String,
        /// The variable name asked for.
        name: String,
        /// Why it cannot be used (e.g. `type String is not supported (...)`).
        why: String,
    },
    /// A recorder specification problem (alias, decimation).
    #[error("recorder: {what}")]
    Recorder {
        /// The problem, e.g. "alias 'w' is used twice".
        what: String,
    },
    /// A snapshot taken from a different system.
    #[error("snapshot does not fit this system: {why}")]
    SnapshotMismatch {
        /// The instance names of the snapshot and of this system.
        why: String,
    },
    /// An instance-level error (block error with instance, kind and time; lifecycle; checked set).
    #[error(transparent)]
    Instance(#[from] torsion_core::Error),
    /// A block could not be constructed from the registry (unknown kind, bad structural
    /// argument, bad parameter); boxed to keep `Error` small.
    #[error(transparent)]
    Build(Box<torsion_blocks::BuildError>),
    /// I/O error while reading a description or writing results.
    #[error("I/O error on {target}: {source}")]
    Io {
        /// The file read or written (or the name given to a `write_csv_to`).
        target: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// An output file that is not ours to write ([`torsion_core::output`]: a foreign file, a
    /// link, a FIFO, a device, a folder) or could not be written.
    #[error(transparent)]
    Output(#[from] torsion_core::output::OutputError),
    /// CSV error while writing results.
    #[error("CSV error on {target}: {source}")]
    Csv {
        /// The CSV file written (or the name given to a `write_csv_to`).
        target: String,
        /// The underlying error.
        source: csv::Error,
    },
    /// An error of one element of a [`crate::SystemDesc`], `at` its JSON path
    /// (`instances[2]`, `connections[0]`, `recording.vars[1].alias`).
    #[error("{at}: {source}")]
    At {
        /// JSON path of the element, e.g. `connections[0]`.
        at: String,
        /// The error of that element.
        source: Box<Error>,
    },
    /// An error found while checking the description file `file`.
    #[error("{file}: {source}")]
    In {
        /// Path of the description file.
        file: String,
        /// The error found in it.
        source: Box<Error>,
    },
    /// A description file that is not valid JSON or does not have the shape of a description.
    #[error("{file}:{line}:{column}: at '{path}': {msg}")]
    Json {
        /// Path of the file, or the name given to [`crate::SystemDesc::from_json`].
        file: String,
        /// Line of the error, 1-based.
        line: usize,
        /// Column of the error, 1-based.
        column: usize,
        /// JSON path of the offending value, e.g. `instances[2].params.Kp` (`.` for the whole document).
        path: String,
        /// serde_json's message without its position.
        msg: String,
    },
    /// A description whose `format` is not `torsion-system`.
    #[error("not a torsion system description: \"format\" is \"{found}\", expected \"torsion-system\"")]
    DescFormat {
        /// The `format` value found.
        found: String,
    },
    /// A description of another version.
    #[error("system description version {found} is not supported; this build reads version {supported}")]
    DescVersion {
        /// The `version` value found.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
    /// An FMU instance that cannot be opened, instantiated or run (file, function, time).
    #[error(transparent)]
    Fmu(Box<torsion_fmu::FmuError>),
    /// Anything else raised by a user observer or manipulator, as a sentence.
    #[error("{0}")]
    Other(String),
}

impl From<torsion_blocks::BuildError> for Error {
    fn from(e: torsion_blocks::BuildError) -> Self {
        Error::Build(Box::new(e))
    }
}
