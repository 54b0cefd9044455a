//! # torsion-fmi — FMI 2.0 Co-Simulation export of torsion's blocks
//!
//! (being built under issue 5; see `docs/fmi.md`)
pub mod config;
pub mod doc;
pub mod ffi;
pub mod model;
pub mod slave;
pub mod uri;
