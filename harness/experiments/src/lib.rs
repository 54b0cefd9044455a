//! # torsion-experiments — the papers' experiments, built on the master
//!
//! The generic co-simulation (descriptions, builder, systems, observers, metrics, studies) is
//! `torsion_master`; this crate holds what is specific to the papers' bench and its designs:
//!
//! - [`bench`]: the paper-000 test bench assembled from
//!   [`torsion_blocks::plant::BenchParams`] (plain `TwoMass`, or the split layout rotor —
//!   Backlash — drive — Shaft — load) with stable port paths, as builder calls
//!   ([`bench::add_bench`]) or as data ([`bench::bench_wiring`]);
//! - [`Experiment`]: the closed-loop speed-step experiment on the bench (000 Sec. IV) as a
//!   [`torsion_master::SystemDesc`] ([`Experiment::desc`]) — what the rhai `bench_system`,
//!   `torsion demo`, `torsion sweep` and the perf workloads run;
//! - [`design`]: the design step, the CRA design of 000 at the bench's `q` in physical units
//!   ([`torsion_design::Gains`]);
//! - [`commission`]: the one-command design of `torsion design` from a plant file (IP, m-IP,
//!   m-IPD by CRA; PI, PID by partial pole placement with the J1 argmax and the ω_δmax cap);
//! - [`qsweep`]: the q sweep of `torsion sweep` on the study machinery;
//! - [`workloads`]: the experiments the benchmarks and the comparison run (the IP bench of
//!   000 Fig. 13, its sweep variant, its linear loop, the backlash bench, a Monte Carlo study).
#![forbid(unsafe_code)]

pub mod bench;
pub mod commission;
pub mod design;
mod error;
mod experiment;
pub mod qsweep;
pub mod workloads;

pub use error::Error;
pub use experiment::Experiment;
