//! Errors of code generation: each names the instance, variable or file it is about.

use std::path::PathBuf;
use thiserror::Error;

/// Why a description cannot be generated, or the generated crate cannot be written.
#[derive(Debug, Error)]
pub enum CodegenError {
    /// The description itself is invalid (the master's error, with its JSON path).
    #[error(transparent)]
    Master(#[from] torsion_master::Error),
    /// An FMU instance: generated code holds torsion blocks only.
    #[error(
        "instance '{instance}' is an FMU ({path}): generated code holds torsion blocks only; replace the FMU by \
         blocks or run the system with the interpreted master"
    )]
    Fmu {
        /// The instance.
        instance: String,
        /// Its FMU file as written in the description.
        path: String,
    },
    /// A block kind the generator has no lowering for.
    #[error(
        "instance '{instance}' is of kind {kind}, which torsion codegen does not support yet; supported: {supported}"
    )]
    UnsupportedKind {
        /// The instance.
        instance: String,
        /// Its block kind.
        kind: String,
        /// The supported kinds, comma-separated.
        supported: String,
    },
    /// A feature of the description the generated step does not have.
    #[error("{what} is not supported by torsion codegen: {why}")]
    Unsupported {
        /// The element of the description, e.g. "coupling \"jacobi\"".
        what: String,
        /// What the generated code does instead or what to change.
        why: String,
    },
    /// `--only NAME` names no instance.
    #[error("--only {name}: no instance of that name; instances: {known}")]
    UnknownOnly {
        /// The name given.
        name: String,
        /// The instance names of the description.
        known: String,
    },
    /// A name that gives no C and Rust identifier, or two names that give the same one.
    #[error("{what} '{name}' {why}")]
    BadName {
        /// What the name is of, e.g. "crate name", "output".
        what: &'static str,
        /// The name.
        name: String,
        /// What is wrong with it.
        why: String,
    },
    /// A block refused the parameters while lowering (already checked by the master: a bug).
    #[error("instance '{instance}': {source}")]
    Block {
        /// The instance.
        instance: String,
        /// The block's error.
        source: torsion_core::BlockError,
    },
    /// The output folder exists, is not empty and was not written by torsion codegen.
    #[error(
        "{}: the folder exists and was not written by torsion codegen (no {MARKER} in it); give a new or empty folder",
        dir.display()
    )]
    NotOurs {
        /// The folder.
        dir: PathBuf,
    },
    /// Writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
}

/// The file that marks a folder as written by `torsion codegen` (it lists the files written).
pub const MARKER: &str = ".torsion-codegen";
