//! SSP 1.0 (System Structure and Parameterization) for torsion systems: [`export`] a
//! [`SystemDesc`](torsion_master::SystemDesc) as a `.ssp` archive that libcosim and FMPy
//! run, and [`import`] a `.ssp` back into a description (torsion's own FMUs become native
//! blocks again). The mapping, the supported subset and a worked example: docs/ssp.md.

#![forbid(unsafe_code)]

pub mod error;
pub mod export;
pub mod fmu;
pub mod import;
pub mod ssd;
pub mod units;

pub use error::Error;
pub use export::{export, ssd_text, ExportOptions, Exported};
pub use import::{import, import_ssd};
