//! # torsion-fmi-schema — the FMI 2.0 / 3.0 vocabulary of torsion
//!
//! One crate for what export (`torsion-fmi`), import (`torsion-fmu`) and SSP (`torsion-ssp`)
//! say about FMI, so that they say it once:
//! - [`model`]: the model description as data — variables of every type, scalar and array
//!   ([`VarType`], [`Variable`], [`Dimension`]), causality, variability, initial, units and display
//!   units, type definitions, `DefaultExperiment`, the Model Exchange / Co-Simulation / Scheduled
//!   Execution interfaces with their capability flags, `ModelStructure`;
//! - [`read()`]: the one `modelDescription.xml` reader (bounded, linear, values checked, errors with
//!   line and column); [`write()`]: the one writer;
//! - [`FmiVersion`] and [`Status`];
//! - [`arrays`]: FMI 3 array extents and 1-based element names (`x[1]`, `A[1,2]`);
//! - [`platform`]: the one platform table (`binaries/<folder>/`);
//! - [`c`]: the C types and the function types of `fmi2FunctionTypes.h` and `fmi3FunctionTypes.h`,
//!   checked against the official headers by `tests/c_headers.rs`.
//!
//! ```
//! let md = torsion_fmi_schema::read(r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t">
//!   <CoSimulation modelIdentifier="m"/>
//!   <ModelVariables><Float64 name="x" valueReference="1" causality="output"><Dimension start="3"/></Float64></ModelVariables>
//! </fmiModelDescription>"#)?;
//! assert_eq!(md.variables[0].dimensions, [torsion_fmi_schema::Dimension::Fixed(3)]);
//! let again = torsion_fmi_schema::read(&torsion_fmi_schema::write(&md))?;
//! assert_eq!(again.variables[0].name, "x");
//! # Ok::<(), torsion_fmi_schema::ReadError>(())
//! ```
//!
//! See docs/fmi.md, "The FMI vocabulary".
#![forbid(unsafe_code)]

pub mod arrays;
pub mod c;
pub mod model;
pub mod platform;
pub mod read;
pub mod version;
pub mod write;

pub use model::*;
pub use read::{read, read_from, read_with, ReadError, ReadErrorKind, ReadOptions, MAX_BYTES};
pub use version::{FmiVersion, Status};
pub use write::{real_text, write, xml_escape};
