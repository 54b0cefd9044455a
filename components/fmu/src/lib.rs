//! # torsion-fmu — FMI 2.0 and FMI 3.0 Co-Simulation FMUs as torsion blocks
//!
//! ```no_run
//! use torsion_fmu::Fmu;
//! let fmu = Fmu::open("plant.fmu")?;               // unpack, parse, load, resolve (cached per file)
//! let mut plant = fmu.instantiate("plant")?;       // a torsion_core::Instance
//! plant.set("Jm", 4e-3).unwrap();
//! # Ok::<(), torsion_fmu::FmuError>(())
//! ```
//!
//! - [`Fmu`] ([`fmu`]): an opened FMU — the archive unpacked into a private
//!   temporary folder (removed when the last user is gone), `modelDescription.xml`
//!   parsed ([`model`]), the platform binary loaded with every function resolved
//!   up front ([`abi`], the only `unsafe` code). One loaded binary serves all
//!   instances of the FMU.
//! - [`FmuBlock`] ([`block`]): one FMU instance behind [`torsion_core::Block`];
//!   [`Fmu::instantiate`] wraps it in a [`torsion_core::Instance`] for the master.
//! - [`check`]: an instance for checking a system only, from the model description
//!   alone (nothing unpacked, loaded or instantiated).
//! - [`isolate`]: instances in a host process ([`isolate::IsolatedBlock`], one host per
//!   [`isolate::Group`]), so that a crash or a hang of the FMU is an error of that instance.
//! - log messages of the FMU go to a [`torsion_core::log::LogSink`] (instance
//!   name, category, level), by default [`torsion_core::log::global`].
//!
//! See `docs/fmi.md` ("Import") for the variable mapping, the calling sequence,
//! threads, and the limits.

pub mod abi;
pub mod block;
pub mod check;
pub mod error;
pub mod exact;
pub mod fmu;
pub mod isolate;
pub mod me;
pub mod model;

pub use block::FmuBlock;
pub use error::FmuError;
pub use fmu::{Fmu, InstanceOptions, OpenOptions, VarMap};
pub use model::FmiVersion;
pub use torsion_fmi_schema::InterfaceKind;

#[cfg(test)]
mod tests {
    /// Thread rules (docs/fmi.md, "Threads"): an instance may move between threads
    /// (`Send`; it is used by one thread at a time, so it need not be `Sync`); an opened FMU is shared
    /// by instances on any thread (`Send + Sync`).
    #[test]
    fn instances_are_send_and_fmus_are_send_and_sync() {
        fn send<T: Send>() {}
        fn sync<T: Sync>() {}
        send::<crate::FmuBlock>();
        send::<crate::Fmu>();
        sync::<crate::Fmu>();
        send::<std::sync::Arc<crate::Fmu>>();
    }
}
