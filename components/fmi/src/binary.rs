//! Finding and checking the FMU binary: the cdylib `libtorsion_fmi.so` that
//! Cargo builds from this crate next to the rlib the exporter runs from.
//!
//! # Where it is looked for, in order
//! 1. the path given in [`crate::Settings::binary`] (CLI `--binary`);
//! 2. the environment variable `TORSION_FMI_BINARY`;
//! 3. next to the running executable: `DIR/`, `DIR/deps/`, `DIR/../`, `DIR/../deps/`
//!    with `DIR` = the folder of [`std::env::current_exe`]. This covers
//!    `target/<profile>/torsion` (the CLI) and `target/<profile>/deps/<test>`
//!    (integration tests): whenever Cargo compiles `torsion-fmi` — also as a
//!    dependency of the CLI or of a test — it emits the cdylib into
//!    `target/<profile>/deps/` (and, when the package is selected, a copy in
//!    `target/<profile>/`).
//!
//! # What is checked
//! A candidate is accepted only if (a) its dynamic symbol table exports exactly
//! the 34 FMI 2.0 Co-Simulation functions ([`crate::ffi::FMI2_CS_FUNCTIONS`]) and
//! the 75 FMI 3.0 functions ([`crate::ffi3::FMI3_FUNCTIONS`]), and
//! (b) its bytes contain the exporter's own [`crate::ffi::BUILD_TAG`], a hash of
//! every source file of `torsion-fmi`, `torsion-core` and `torsion-blocks`
//! computed by `build.rs`. So the packed binary always runs the same block code
//! as the exporter; a stale `.so` (built from older sources, another profile's
//! leftover, another checkout) is reported and skipped. Among several valid
//! candidates of step 3 the first in the order above wins.
#![forbid(unsafe_code)]

use crate::ffi::{BUILD_TAG, FMI2_CS_FUNCTIONS};
use crate::ffi3::FMI3_FUNCTIONS;
use object::{Object, ObjectSymbol};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// File name of the cdylib on this platform (`libtorsion_fmi.so` on Linux).
pub fn file_name() -> String {
    format!("{}torsion_fmi{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX)
}

/// The platform folder under `binaries/` for FMI version `fmi` on this machine (the table of
/// [`torsion_fmi_schema::platform`]); `None` on a machine the standard names no folder for.
pub fn platform_of(fmi: crate::slave::FmiVersion) -> Option<&'static str> {
    torsion_fmi_schema::platform::folder(fmi)
}

/// Problems with the FMU binary.
#[derive(Debug, Error)]
pub enum BinaryError {
    #[error("cannot read the FMU binary {path}: {source}")]
    /// A file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    #[error("{path} is not a shared library this exporter can read: {why}")]
    /// The file does not parse as an ELF, Mach-O or PE object file.
    NotALibrary {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        why: String,
    },
    #[error(
        "{path} does not export the FMI 2.0 and FMI 3.0 Co-Simulation functions exactly: missing [{missing}], unexpected [{extra}]"
    )]
    /// The exported functions differ from [`exported_functions`].
    Symbols {
        /// The library.
        path: PathBuf,
        /// Expected functions it does not export, comma-separated.
        missing: String,
        /// Exported symbols that are not expected, comma-separated.
        extra: String,
    },
    #[error(
        "{path} was built from other sources than this exporter (its build tag is not '{tag}'); \
         rebuild it with `cargo build -p torsion-fmi` (same profile as the exporter) or pass the matching binary"
    )]
    /// The library does not contain this exporter's [`BUILD_TAG`].
    Stale {
        /// The library.
        path: PathBuf,
        /// The build tag looked for.
        tag: &'static str,
    },
    #[error(
        "the FMU binary {name} was not found; looked in: {looked}. Build it with `cargo build -p torsion-fmi` \
         (it lands in target/<profile>/), or pass its path with --binary / TORSION_FMI_BINARY"
    )]
    /// No candidate file exists.
    NotFound {
        /// The file name looked for ([`file_name`]).
        name: String,
        /// The candidate paths, comma-separated.
        looked: String,
    },
    #[error("no valid FMU binary found; candidates rejected: {rejected}")]
    /// Candidate files exist, but each failed [`check`].
    AllRejected {
        /// Each candidate's error, `; `-separated.
        rejected: String,
    },
}

/// The defined dynamic (exported) function symbols of a shared library.
pub fn exported_symbols(path: &Path) -> Result<Vec<String>, BinaryError> {
    let data = std::fs::read(path).map_err(|source| BinaryError::Read { path: path.into(), source })?;
    let file =
        object::File::parse(&*data).map_err(|e| BinaryError::NotALibrary { path: path.into(), why: e.to_string() })?;
    let mut names: Vec<String> = file
        .dynamic_symbols()
        .filter(|s| s.is_definition() && s.is_global())
        .filter_map(|s| s.name().ok().map(str::to_string))
        .filter(|n| !n.is_empty())
        .collect();
    if names.is_empty() {
        // Mach-O and PE list their exports outside the dynamic symbol table.
        if let Ok(ex) = file.exports() {
            names = ex.iter().map(|e| String::from_utf8_lossy(e.name()).trim_start_matches('_').to_string()).collect();
        }
    }
    names.sort();
    names.dedup();
    Ok(names)
}

/// Binaries already checked in this process: (path, length, modification time).
static CHECKED: std::sync::Mutex<Vec<(PathBuf, u64, std::time::SystemTime)>> = std::sync::Mutex::new(Vec::new());

fn identity(path: &Path) -> Option<(PathBuf, u64, std::time::SystemTime)> {
    let m = std::fs::metadata(path).ok()?;
    Some((path.to_path_buf(), m.len(), m.modified().ok()?))
}

/// The functions the FMU binary exports: the 34 FMI 2.0 CS functions and the 75 FMI 3.0 functions, sorted.
pub fn exported_functions() -> Vec<&'static str> {
    let mut v: Vec<&str> = FMI2_CS_FUNCTIONS.iter().chain(FMI3_FUNCTIONS.iter()).copied().collect();
    v.sort();
    v
}

/// Check that `path` exports exactly [`exported_functions`] and carries [`BUILD_TAG`]
/// (remembered for the process while the file's length and modification time stay the same).
pub fn check(path: &Path) -> Result<(), BinaryError> {
    let id = identity(path);
    let mut cache = CHECKED.lock().unwrap_or_else(|p| p.into_inner());
    if id.as_ref().is_some_and(|i| cache.contains(i)) {
        return Ok(());
    }
    check_uncached(path)?;
    cache.extend(id);
    Ok(())
}

fn check_uncached(path: &Path) -> Result<(), BinaryError> {
    let names = exported_symbols(path)?;
    let want = exported_functions();
    let missing: Vec<&str> = want.iter().copied().filter(|f| !names.iter().any(|n| n == f)).collect();
    let extra: Vec<&str> = names.iter().map(String::as_str).filter(|n| !want.contains(n)).collect();
    if !missing.is_empty() || !extra.is_empty() {
        return Err(BinaryError::Symbols { path: path.into(), missing: missing.join(", "), extra: extra.join(", ") });
    }
    let data = std::fs::read(path).map_err(|source| BinaryError::Read { path: path.into(), source })?;
    if !contains(&data, BUILD_TAG.as_bytes()) {
        return Err(BinaryError::Stale { path: path.into(), tag: BUILD_TAG });
    }
    Ok(())
}

fn contains(hay: &[u8], needle: &[u8]) -> bool {
    let Some((&first, rest)) = needle.split_first() else { return false };
    let mut i = 0;
    while let Some(p) = hay[i..].iter().position(|&b| b == first) {
        let at = i + p;
        if hay[at + 1..].starts_with(rest) {
            return true;
        }
        i = at + 1;
    }
    false
}

/// The candidate paths of step 3 (module docs), existing or not.
pub fn candidates() -> Vec<PathBuf> {
    let name = file_name();
    let mut out = Vec::new();
    if let Some(dir) = std::env::current_exe().ok().and_then(|e| e.parent().map(Path::to_path_buf)) {
        for d in [dir.clone(), dir.join("deps"), dir.join(".."), dir.join("../deps")] {
            out.push(d.join(&name));
        }
    }
    out
}

/// Locate the FMU binary (module docs): `explicit` first, then `TORSION_FMI_BINARY`, then [`candidates`].
pub fn locate(explicit: Option<&Path>) -> Result<PathBuf, BinaryError> {
    if let Some(p) = explicit {
        check(p)?;
        return Ok(p.to_path_buf());
    }
    if let Some(p) = std::env::var_os("TORSION_FMI_BINARY").filter(|p| !p.is_empty()) {
        let p = PathBuf::from(p);
        check(&p)?;
        return Ok(p);
    }
    let cands = candidates();
    let mut rejected = Vec::new();
    for c in cands.iter().filter(|c| c.is_file()) {
        match check(c) {
            Ok(()) => return Ok(std::fs::canonicalize(c).unwrap_or_else(|_| c.clone())),
            Err(e) => rejected.push(e.to_string()),
        }
    }
    if rejected.is_empty() {
        Err(BinaryError::NotFound {
            name: file_name(),
            looked: cands.iter().map(|c| c.display().to_string()).collect::<Vec<_>>().join(", "),
        })
    } else {
        Err(BinaryError::AllRejected { rejected: rejected.join("; ") })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn substring_search_and_names() {
        assert!(contains(b"xxtorsion-fmi-build:abc;yy", b"torsion-fmi-build:abc;"));
        assert!(!contains(b"torsion-fmi-build:abd;", b"torsion-fmi-build:abc;"));
        assert!(!contains(b"abc", b""));
        #[cfg(target_os = "linux")]
        assert_eq!(file_name(), "libtorsion_fmi.so");
        assert!(BUILD_TAG.starts_with("torsion-fmi-build:") && BUILD_TAG.ends_with(';'));
    }

    #[test]
    fn a_file_that_is_not_a_library_is_rejected_with_its_path() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("libtorsion_fmi.so");
        std::fs::write(&p, b"not an ELF file").unwrap();
        let e = check(&p).unwrap_err().to_string();
        assert!(e.contains("libtorsion_fmi.so") && e.contains("not a shared library"), "{e}");
        let e = check(&dir.path().join("missing.so")).unwrap_err().to_string();
        assert!(e.contains("cannot read"), "{e}");
    }
}
