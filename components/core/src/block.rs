//! The one trait every torsion block implements.

use crate::error::BlockError;
use crate::spec::BlockSpec;

/// A block: a small causal model shaped after an FMI 2.0 Co-Simulation slave.
///
/// # Values
/// A block does not own its variable values. The caller (an [`crate::Instance`],
/// the master, or the FMI layer) keeps a value vector `v: &mut [f64]` with one
/// entry per row of [`Block::spec`]`().vars`, indexed by value reference.
/// Parameters and inputs are *read* from `v`; outputs and locals are *written*
/// to `v`. Internal state (integrator states, previous samples) lives in the
/// block itself and is exposed through [`Block::state`] / [`Block::set_state`].
///
/// # Lifecycle (enforced by [`crate::Instance`], mirrored from FMI 2.0)
/// 1. *instantiate*: the block is constructed; `v` holds the start values.
/// 2. parameters are set in `v` by value reference.
/// 3. [`Block::configure`] validates the parameters and precomputes derived
///    quantities (discretized matrices, gains). Called again whenever a tunable
///    parameter changes between steps.
/// 4. [`Block::initialize`] sets the internal state at `t0` and writes the
///    initial outputs. The instance calls it once per initialization, at the
///    first read or at the end of initialization, with the values then; a
///    parameter changed later in initialization calls it again, an input changed
///    later only re-evaluates the outputs (step 5), as the master's first
///    connection transfer at `t0` does (with this rule the exported bench runs
///    in libcosim as in torsion's master: harness/ssp/tests/ssp_interop.rs).
/// 5. per communication point `t`: inputs are written into `v`, then
///    [`Block::evaluate`] computes the outputs that depend directly on inputs
///    (direct feedthrough). It must be *idempotent* (no state change): it may
///    be called several times at the same `t`.
/// 6. [`Block::do_step`]`(t, h)` advances the state from `t` to `t + h` with the
///    inputs held at their values in `v` (zero-order hold) and writes the
///    state-only outputs at `t + h`; a master may make it in two calls instead,
///    [`Block::post_step`] then [`Block::finish_step`], with other blocks' steps between.
/// 7. terminate / reset are handled by the instance (a reset goes back to 1).
///
/// # Errors
/// Errors name the variable, the value and the allowed range; the instance adds
/// the instance name, block kind and time.
pub trait Block: Send {
    /// The static variable table and capabilities.
    fn spec(&self) -> &BlockSpec;

    /// Validate parameters in `v` (beyond the per-variable ranges of the spec,
    /// which the instance has already checked) and precompute derived data.
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError>;

    /// Set the internal state at `t0` from parameters/start values and write
    /// all outputs at `t0`.
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError>;

    /// Write the direct-feedthrough outputs at the current time from the state
    /// and the current inputs in `v`. Must not change the state. The default
    /// does nothing (blocks without feedthrough). An error (an imported FMU's
    /// failed call, say) ends the step with that error; a native block's
    /// evaluation does not fail.
    fn evaluate(&mut self, _t: f64, _v: &mut [f64]) -> Result<(), BlockError> {
        Ok(())
    }

    /// Advance the state from `t` to `t + h` with inputs held, then write the
    /// outputs that depend on the state only. A block that ends the simulation
    /// (an FMU's request) writes every output and returns [`BlockError::Terminated`]:
    /// the step is complete and the master's run ends at its end.
    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError>;

    /// The first half of a two-phase [`Block::do_step`]`(t, h)`: a block whose step runs
    /// elsewhere (an FMU in a host process) may only *post* it, reading its inputs from `v`,
    /// and return `Ok(true)`; the step is then complete only after [`Block::finish_step`],
    /// which writes the outputs into `v`. A master posts the steps of all instances of a
    /// base step before it finishes any (they are independent), so that the posted steps of
    /// the FMUs of one host travel in one exchange. `Ok(false)`: the step is complete, as
    /// after `do_step` (the default does the whole `do_step`). Errors as of `do_step`.
    fn post_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<bool, BlockError> {
        self.do_step(t, h, v).map(|()| false)
    }

    /// Complete the step posted by [`Block::post_step`] (called once after each `Ok(true)`,
    /// before any other call): write its outputs into `v`; its error, if it failed (naming
    /// the call that failed, as `do_step`'s would). The default does nothing.
    fn finish_step(&mut self, _v: &mut [f64]) -> Result<(), BlockError> {
        Ok(())
    }

    /// Sample time of a sampled block (controllers, encoders), known after
    /// [`Block::configure`]. `None` for blocks that accept any step.
    fn sample_time(&self) -> Option<f64> {
        None
    }

    /// Whether a sampled block keeps its meaning when `evaluate` sees the inputs its last
    /// `do_step` consumed (Jacobi coupling: inputs transferred after the evaluation), e.g.
    /// the `Encoder`, which then outputs the reading of its latest sample. `false`: the
    /// master warns about such a block under Jacobi coupling (`System::warnings`).
    fn tolerates_stale_input(&self) -> bool {
        false
    }

    /// Append the internal state (not the value vector) to `out`. `&mut self`
    /// and the `Result` let a block whose state lives elsewhere (an imported
    /// FMU's `fmi2GetFMUstate`) fetch it and report a failure.
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError>;

    /// Restore the internal state from a slice written by [`Block::state`].
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError>;
}

/// Helper for [`Block::set_state`]: copy `s` into `dst` after a length check.
pub fn restore_into(dst: &mut [f64], s: &[f64]) -> Result<(), BlockError> {
    if dst.len() != s.len() {
        return Err(BlockError::BadState { expected: dst.len(), got: s.len() });
    }
    dst.copy_from_slice(s);
    Ok(())
}

/// Helper for sampled blocks: `h` must equal `ts` to within 1e-9 relative.
#[inline]
pub fn check_sample_step(h: f64, ts: f64) -> Result<(), BlockError> {
    if h == ts || (h - ts).abs() <= 1e-9 * ts {
        Ok(())
    } else {
        Err(BlockError::StepMismatch { h, ts })
    }
}
