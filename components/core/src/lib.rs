//! # torsion-core — the block interface
//!
//! Every torsion block implements [`Block`] and publishes a [`BlockSpec`]: an
//! FMI 2.0-shaped variable table (name, value reference, causality,
//! variability, type, unit, start, min/max, description, direct-feedthrough
//! dependencies). [`Instance`] wraps a block with its value vector and enforces
//! the FMI lifecycle (instantiate → initialize at `t0` → `do_step(t, h)` →
//! terminate; reset), checks every set/get, and takes owned [`Snapshot`]s.
//!
//! Where things are:
//! - [`var`]: variable rows ([`VarSpec`]) and their enums;
//! - [`spec`]: the table of a block kind ([`BlockSpec`]);
//! - [`block`]: the [`Block`] trait and its lifecycle contract;
//! - [`instance`]: the checked FMI-style wrapper;
//! - [`error`]: [`BlockError`] (from block code) and [`Error`] (with instance names);
//! - [`fmt`]: numbers in messages ([`fmt_num`], about 6 significant digits);
//! - [`output`]: the one file writer ([`output::OutFile`]: never over a file torsion did not write);
//! - [`hash`]: FNV-1a ([`hash::fnv1a64`], [`hash::fnv1a128`]);
//! - [`mod@log`]: log records of running blocks ([`log::LogSink`], [`log::MemoryLog`]).
#![forbid(unsafe_code)]

pub mod block;
pub mod error;
pub mod fmt;
pub mod hash;
pub mod instance;
pub mod log;
pub mod output;
pub mod spec;
pub mod var;

pub use block::{check_sample_step, restore_into, Block};
pub use error::{BlockError, Error, Phase};
pub use fmt::{clip_text, fmt_num, shorten_long_numbers, Num, MAX_ECHO_CHARS};
pub use hash::{fnv1a128, fnv1a64};
pub use instance::{first_non_finite, Instance, Snapshot};
pub use spec::BlockSpec;
pub use var::{Causality, Initial, ValueRef, VarSpec, VarType, Variability};

#[cfg(test)]
mod tests;
