//! Errors of the benchmark workloads: the facts of the failing layer, passed through.
//! The large error types of the other crates are boxed (`Result` stays small on the hot paths).

use thiserror::Error;

/// An error while building or running a benchmark workload.
#[derive(Debug, Error)]
pub enum Error {
    /// The master refused or failed the system (description, build, run).
    #[error(transparent)]
    Harness(Box<torsion_master::Error>),
    /// A paper experiment could not be defined, designed or described.
    #[error(transparent)]
    Experiment(Box<torsion_experiments::Error>),
    /// A block could not be made from its kind, arguments and parameters.
    #[error(transparent)]
    Build(Box<torsion_blocks::BuildError>),
    /// A block call of a hand-fused loop failed, or an FMU of the comparison could not be used.
    #[error(transparent)]
    Block(#[from] torsion_core::BlockError),
    /// An instance call of a hand-fused loop failed.
    #[error(transparent)]
    Instance(Box<torsion_core::Error>),
    /// An inertia chain needs at least one body.
    #[error("an inertia chain needs n >= 1 bodies, got n = {n}")]
    BadChain {
        /// The number of bodies asked for.
        n: usize,
    },
    /// A hand-fused loop was given an experiment it is not written for, or failed inside.
    #[error("fused loop: {what}")]
    Fused {
        /// What is wrong.
        what: String,
    },
    /// A sweep was asked with bad settings.
    #[error("sweep: {what}")]
    BadSweep {
        /// What is wrong.
        what: String,
    },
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
boxed_from!(torsion_master::Error => Harness, torsion_blocks::BuildError => Build,
    torsion_core::Error => Instance, torsion_experiments::Error => Experiment);
