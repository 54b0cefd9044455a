//! [`Error`]: every failure names the file and the element it came from.

use thiserror::Error;

/// An SSP export or import error.
#[derive(Debug, Error)]
pub enum Error {
    /// Something in `file` at `element` (an XML element, a zip entry, a JSON path) is wrong.
    #[error("{file}: {element}: {msg}")]
    At {
        /// The `.ssp` (or `file.ssp!entry`) or description file.
        file: String,
        /// The element, e.g. `<ssd:Component name="ctrl"> (line 12)`, a zip entry or a JSON path.
        element: String,
        /// What is wrong with it.
        msg: String,
    },
    /// The system description itself does not check (export) or the imported one does not (import).
    #[error("{file}: {source}")]
    Master {
        /// The `.ssp` or description file.
        file: String,
        /// The master's error (with its own JSON path or instance).
        source: Box<torsion_master::Error>,
    },
    /// An FMU of a component could not be exported.
    #[error("{file}: component '{component}': {source}")]
    Fmu {
        /// The `.ssp` being written.
        file: String,
        /// The component (instance) whose FMU failed.
        component: String,
        /// The exporter's error.
        source: Box<torsion_fmi::ExportError>,
    },
    /// Reading or writing a file failed.
    #[error("{file}: {msg}")]
    Io {
        /// The file (or folder) read or written.
        file: String,
        /// The operating system's message, with what was being done.
        msg: String,
    },
}

impl Error {
    pub(crate) fn at(file: &str, element: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::At { file: file.to_string(), element: element.into(), msg: msg.into() }
    }
}
