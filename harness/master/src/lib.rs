//! # torsion-master — fixed-step multi-rate co-simulation master
//!
//! Roles (after libcosim): the *master algorithm* ([`System`]) owns the
//! instances and steps them; *observers* ([`Observer`], [`Recorder`],
//! [`StreamRecorder`]) only read; *manipulators* ([`Manipulator`],
//! [`ScheduledSet`]) make scripted changes through the checked instance API.
//!
//! - [`SystemBuilder`]: `add` instances, `rate`, `connect("src.out", "dst.in")`,
//!   `coupling`, `observe`, `manipulate`, then `build(base_step, t0)`, which checks
//!   everything (see [`Error`]), initializes every instance at `t0`, orders the
//!   evaluation by direct feedthrough and runs the communication point at `t0`.
//! - [`System`]: `step`, `run_steps`, `run_until`, `time`, `step_count`, `get`,
//!   `set`, `snapshot`/`restore`, `terminate`.
//!
//! Time is the integer step count `k`; `t_k = t0 + (k as f64) * h`, never an
//! accumulated sum. One base step `k → k+1` (Gauss–Seidel):
//!
//! ```text
//!   do_step(t_k, m_i·h) of every instance i active at k (k % m_i == 0)
//!   k += 1; publish the outputs of slow instances whose macro step ends at k
//!   manipulators(k)
//!   communication point at t_k: for each evaluate event (feedthrough order), if active:
//!       copy its inputs from sources already final (each value checked finite), evaluate(t_k)
//!     then the remaining ("late") copies into active instances
//!   observers(k)
//! ```
//!
//! Non-finite values are refused where they leave an instance (connection
//! transfers, recorder rows), naming the source variable and the call that made
//! it; a sweep of every output and local at the end of each run call catches the
//! values nobody reads.
//!
//! The papers' bench, its experiment and sweeps are built on this crate in
//! `torsion-experiments`.
//!
//! See `docs/architecture.md` for the multi-rate semantics, the delay each
//! connection adds in each [`Coupling`], and error handling.
#![forbid(unsafe_code)]
// `u64::is_multiple_of` needs Rust 1.87; the workspace declares rust-version 1.85.
#![allow(clippy::manual_is_multiple_of)]

mod builder;
pub mod desc;
mod error;
mod manipulate;
pub mod metrics;
mod observe;
mod schedule;
mod state;
pub mod study;
mod system;
mod view;

pub use builder::SystemBuilder;
pub use desc::{Change, Connection, InstanceDesc, Kind, Params, Record, Recording, Simulation, SystemDesc};
pub use error::Error;

/// Most base steps a time may lie from the start (`k = (t − t0)/h`): below 2^53, so every
/// `t0 + k·h` is computed from an exact integer.
pub const MAX_GRID_STEPS: u64 = 9_000_000_000_000_000;
pub use manipulate::{FnManipulator, Manipulator, ScheduledSet};
pub use observe::{AsAny, FnObserver, Handle, Observer, Recorder, StreamRecorder};
pub use system::{Coupling, Ended, RunResult, System, SystemSnapshot};
pub use view::{split_path, SystemMut, SystemView, VarId};

#[cfg(test)]
mod tests;
