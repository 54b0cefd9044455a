//! Errors of the experiments: a bench option out of range, a sweep point outside the
//! paper's range, or the facts of the failing layer (bench, design, master) passed through.
//! The large error types of the other crates are boxed (`Result` stays small).

use thiserror::Error;

/// An error while defining, designing or building an experiment.
#[derive(Debug, Error)]
pub enum Error {
    /// A bench experiment option out of range.
    #[error("bench experiment ({controller}): option '{option}' = {value} is not allowed: {allowed}")]
    BenchOption {
        /// Block kind of the experiment's controller.
        controller: String,
        /// Name of the option, e.g. `limit`, `backlash`.
        option: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range with its unit, e.g. `> 0 (N.m)`.
        allowed: &'static str,
    },
    /// The inertia ratio of a sweep point is outside (0, 1).
    #[error("inertia ratio q = {q} is outside the open interval (0, 1) (000 eq. 5)")]
    BadQ {
        /// The ratio asked for.
        q: f64,
    },
    /// A study of the experiments could not be set up or run (its message).
    #[error("sweep: {what}")]
    BadSweep {
        /// What is wrong.
        what: String,
    },
    /// A bench configuration outside the paper's (flywheels, shaft).
    #[error(transparent)]
    Bench(#[from] torsion_blocks::plant::BenchError),
    /// The controller design failed.
    #[error("design: {0}")]
    Design(Box<torsion_design::DesignError>),
    /// The master refused or failed the system (description, build, run).
    #[error(transparent)]
    Master(Box<torsion_master::Error>),
    /// A block could not be made from its kind, arguments and parameters.
    #[error(transparent)]
    Build(Box<torsion_blocks::BuildError>),
}

macro_rules! boxed_from {
    ($($ty:ty => $var:ident),*) => {$(
        impl From<$ty> for Error {
            fn from(e: $ty) -> Self {
                Error::$var(Box::new(e))
            }
        }
    )*};
}
boxed_from!(torsion_master::Error => Master, torsion_blocks::BuildError => Build,
    torsion_design::DesignError => Design);
