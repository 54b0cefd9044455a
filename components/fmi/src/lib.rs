//! # torsion-fmi — FMI 2.0 and FMI 3.0 Co-Simulation export of torsion's blocks
//!
//! One crate, two halves of one compilation:
//! - the **cdylib** `libtorsion_fmi.so` is the generic FMU binary: it exports the
//!   34 FMI 2.0 Co-Simulation functions ([`ffi`]) and the 75 FMI 3.0 functions
//!   ([`ffi3`], Co-Simulation; the Model Exchange ones answer an error) — with the shared checked helpers of
//!   [`abi`] the only `unsafe` code — over one safe slave ([`slave`], FMU states
//!   in [`fmustate`]) that wraps a [`torsion_core::Instance`]; at instantiation
//!   it reads `resources/torsion.json` ([`config`]) to build the block of that FMU;
//! - the **rlib** is the exporter: [`export()`] writes `KIND.fmu` with
//!   `modelDescription.xml` ([`model`] for FMI 2.0, [`model3`] for FMI 3.0 with
//!   the arrays of [`arrays`]), the binary ([`binary`] finds and checks it), the
//!   resources and `documentation/index.html` ([`doc`]).
//!
//! ```no_run
//! use torsion_fmi::{export, Settings};
//! let fmu = export("TwoMass", &Settings::new().set("Ks", 2.4504), "out/TwoMass.fmu".as_ref())?;
//! println!("{} (GUID {})", fmu.path.display(), fmu.guid);
//! # Ok::<(), torsion_fmi::ExportError>(())
//! ```
//!
//! See `docs/fmi.md` for the FMU layout, the calling sequence and an FMPy example.
pub mod abi;
pub mod arrays;
pub mod binary;
pub mod config;
pub mod doc;
pub mod export;
pub mod ffi;
pub mod ffi3;
pub mod fmustate;
pub mod model;
pub mod model3;
pub mod slave;
pub mod uri;

pub use binary::BinaryError;
pub use export::{export, prepare, ExportError, Exported, FmiVersion, Prepared, Settings};
