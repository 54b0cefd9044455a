//! # torsion-perf — benchmark workloads shared by the criterion benches and the side-by-side
//! comparison (`cargo run -p torsion-perf --release --bin compare`)
//!
//! - the papers' workloads are [`torsion_experiments::workloads`]: the IP bench experiment of
//!   000 Sec. IV as a [`torsion_experiments::Experiment`] (Step, IP with its ±3.84 N·m limit,
//!   Encoder 8000 ppr, TwoMass of bench (0, 5)), its q-sweep variant, its linear loop, the
//!   backlash bench (the same experiment in the split layout on a 10 µs mechanical base step);
//! - [`experiment`]: a chain of `N` inertias and a streaming recorder of a description's columns;
//! - [`fused`]: the same IP experiment as hand-fused loops without the master (the floor);
//! - [`sweep`]: the hard-wired 1000-run q sweep of IP and m-IP designs in parallel (rayon), with
//!   online step-response metrics and an indicatif progress bar;
//! - [`alloc`]: a counting global allocator for the memory measurements.
//!
//! Results, machine and commands: `docs/performance.md`.

pub mod alloc;
pub mod error;
pub mod experiment;
pub mod fused;
pub mod sweep;

pub use error::Error;
