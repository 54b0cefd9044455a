//! Errors of blocks and instances. Every variant carries the facts a user needs
//! to fix the problem: which instance, which variable, which value, what is allowed.

use thiserror::Error;

/// An error raised by a block's own code. It does not know the instance name;
/// [`crate::Instance`] wraps it into an [`enum@Error`] that does.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BlockError {
    /// A parameter (or input) is outside the allowed range.
    #[error("{var} = {} is out of range: allowed {allowed}", crate::Num(*.value))]
    OutOfRange {
        /// Name of the variable (or of the quantity, e.g. `step size h`).
        var: String,
        /// The rejected value.
        value: f64,
        /// The allowed range in words, e.g. `finite real in (0, inf)`.
        allowed: String,
    },
    /// Two or more parameters are inconsistent with each other.
    #[error("inconsistent parameters: {what}")]
    Inconsistent {
        /// Which parameters contradict each other and how, as a sentence.
        what: String,
    },
    /// A value became NaN or infinite.
    #[error("{var} became non-finite ({value})")]
    NonFinite {
        /// Name of the variable.
        var: String,
        /// Its value (NaN or ±inf).
        value: f64,
    },
    /// A sampled block was stepped with a step that is not its sample time.
    #[error("step size {h} s does not match the sample time {ts} s")]
    StepMismatch {
        /// The step size given (s).
        h: f64,
        /// The block's sample time (s).
        ts: f64,
    },
    /// A state snapshot of the wrong shape was given.
    #[error("state snapshot has {got} values, expected {expected}")]
    BadState {
        /// Number of values the block's state has.
        expected: usize,
        /// Number of values given.
        got: usize,
    },
    /// The block ended the simulation in [`crate::Block::do_step`] (an FMU's request: FMI 2
    /// `fmi2DoStep` returning `fmi2Discard` with `fmi2GetBooleanStatus(fmi2Terminated)` true,
    /// FMI 3 `fmi3DoStep` setting `terminateSimulation`). The step is complete: the outputs
    /// are written at the time `t` the block reached, and the block takes no further step.
    /// A master ends the run at that communication point (docs/fmi.md, "An FMU ends the
    /// simulation"); the instance goes to phase [`Phase::Terminated`].
    #[error("the block ended the simulation at t = {} s: {reason}", crate::Num(*.t))]
    Terminated {
        /// The time the block reached (s): the end of the step, or the FMU's last successful time.
        t: f64,
        /// Why, in words (e.g. `fmi2DoStep returned Discard with fmi2Terminated`).
        reason: String,
    },
    /// Anything else, with a full sentence.
    #[error("{0}")]
    Other(String),
}

impl BlockError {
    /// Error for parameter `var` with `value`, allowed range described by `allowed`.
    pub fn out_of_range(var: &str, value: f64, allowed: impl Into<String>) -> Self {
        BlockError::OutOfRange { var: var.to_string(), value, allowed: allowed.into() }
    }
    /// Error for parameters inconsistent with each other, `what` saying which and how.
    pub fn inconsistent(what: impl Into<String>) -> Self {
        BlockError::Inconsistent { what: what.into() }
    }
}

/// Lifecycle state of an [`crate::Instance`] (FMI 2.0 Co-Simulation states).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Phase {
    /// Constructed or reset: parameters and inputs may be set.
    Instantiated,
    /// Between `enter_initialization(t0)` and `exit_initialization`: parameters and inputs may be
    /// set; a get first configures and initializes the block with the current parameters.
    Initialization,
    /// After `exit_initialization`: `do_step` is allowed; inputs and tunable parameters may be set.
    Stepping,
    /// After `terminate`: values can still be read; only `reset` leaves this phase.
    Terminated,
    /// A previous call failed; only get, reset and drop are allowed.
    Failed,
}

/// An error at instance level: names the instance and its block kind.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// The block reported an error.
    #[error("instance '{instance}' ({kind}) at t = {time} s: {source}")]
    Block {
        /// Instance name.
        instance: String,
        /// Block kind.
        kind: String,
        /// Time of the instance when the error arose (s).
        time: f64,
        /// The block's error.
        source: BlockError,
    },
    /// A value reference beyond the variable table.
    #[error("instance '{instance}' ({kind}): unknown value reference {vr} (the block has {count} variables)")]
    UnknownValueRef {
        /// Instance name.
        instance: String,
        /// Block kind.
        kind: String,
        /// The value reference given.
        vr: u32,
        /// Number of variables in the table (valid references are `0..count`).
        count: usize,
    },
    /// A variable name not in the table.
    #[error("instance '{instance}' ({kind}): no variable named '{name}'; known: {known}")]
    UnknownVariable {
        /// Instance name.
        instance: String,
        /// Block kind.
        kind: String,
        /// The name given.
        name: String,
        /// Comma-separated names of the table.
        known: String,
    },
    /// A name `a[i]` of an element the array `a` does not have (index out of range).
    #[error("instance '{instance}' ({kind}): no variable named '{name}': the index is out of range; {range}")]
    NoElement {
        /// Instance name.
        instance: String,
        /// Block kind.
        kind: String,
        /// The name given.
        name: String,
        /// The array and its elements, e.g. `'a' has 3 elements, a[1] … a[3]`.
        range: String,
    },
    /// A set or get that the variable's causality, type or the lifecycle phase forbids.
    #[error("instance '{instance}' ({kind}): cannot {action} '{var}' in phase {phase:?}: {why}")]
    Forbidden {
        /// Instance name.
        instance: String,
        /// Block kind.
        kind: String,
        /// `"set"` or `"get"`.
        action: &'static str,
        /// Variable name.
        var: String,
        /// Lifecycle phase at the call.
        phase: Phase,
        /// Why the call is refused, in words.
        why: String,
    },
    /// A value that is not allowed for the variable.
    #[error("instance '{instance}' ({kind}): {var} = {} is out of range: allowed {allowed}", crate::Num(*.value))]
    OutOfRange {
        /// Instance name.
        instance: String,
        /// Block kind.
        kind: String,
        /// Variable name.
        var: String,
        /// The rejected value.
        value: f64,
        /// The allowed range in words ([`crate::VarSpec::range_text`]).
        allowed: String,
    },
    /// A lifecycle call in the wrong phase (e.g. `do_step` before initialization).
    #[error("instance '{instance}' ({kind}): '{call}' is not allowed in phase {phase:?}")]
    IllegalCall {
        /// Instance name.
        instance: String,
        /// Block kind.
        kind: String,
        /// Name of the lifecycle call, e.g. `do_step`.
        call: &'static str,
        /// Lifecycle phase at the call.
        phase: Phase,
    },
    /// Slices of different lengths passed to get/set.
    #[error("instance '{instance}': {refs} value references but {values} values")]
    LengthMismatch {
        /// Instance name.
        instance: String,
        /// Number of value references.
        refs: usize,
        /// Number of values (or of output slots).
        values: usize,
    },
}
