//! # torsion-script — rhai experiment scripts, metrics and the runner
//!
//! - [`api`]: the rhai engine with torsion's script API (blocks and systems, the 000 test bench,
//!   the design functions of both papers, series, metrics, assertions, figures, files);
//! - [`metrics`]: re-export of [`torsion_master::metrics`] (`step_info` after python-control,
//!   window statistics, fraction of time at a limit, an oscillation measure);
//! - [`plot`]: SVG figures (plotters, SVG backend only);
//! - [`runner`]: runs scripts, collects assertions and metrics, prints the table and writes
//!   `summary.json` (the library side of `torsion run`).
//!
//! The whole script API with examples: `docs/scripting.md`.
#![forbid(unsafe_code)]

pub mod api;
mod context;
pub use torsion_master::metrics;
pub mod plot;
pub mod runner;

pub use context::set_memory_probe;
pub use context::{charge_output, check_deadline, claim_output, resolve_read, sandbox_args, MANIFEST, MAX_READ_BYTES};
pub use context::{Assertion, Metric};
pub use runner::{
    collect_scripts, run_all, run_script, run_script_with, Limits, RunnerError, RunnerOptions, ScriptReport, Status,
    Summary,
};
