//! The one platform table: the folder under `binaries/` that holds the binary for this machine.
//!
//! | OS / architecture | FMI 2.0 (§2.4) | FMI 3.0 (§2.5.1.1, `<arch>-<os>`) |
//! |-------------------|----------------|-----------------------------------|
//! | Linux x86-64, AArch64 | `linux64` | `x86_64-linux`, `aarch64-linux` |
//! | Linux x86 (32-bit)    | `linux32` | `x86-linux` |
//! | macOS (any)           | `darwin64` | `x86_64-darwin`, `aarch64-darwin` |
//! | Windows x86, x86-64, AArch64 | `win32`, `win64`, `win64` | `x86-windows`, `x86_64-windows`, `aarch64-windows` |
//!
//! Any other machine has no platform folder: [`folder`] answers `None` (an exporter cannot
//! package for it, an importer finds no binary for it), never a guess.

use crate::FmiVersion;

/// FMI 2.0 platform folder of `(os, arch)` (as in `std::env::consts`).
pub fn folder2(os: &str, arch: &str) -> Option<&'static str> {
    Some(match (os, arch) {
        ("linux", "x86_64" | "aarch64") => "linux64",
        ("linux", "x86") => "linux32",
        ("macos", "x86_64" | "aarch64") => "darwin64",
        ("windows", "x86") => "win32",
        ("windows", "x86_64" | "aarch64") => "win64",
        _ => return None,
    })
}

/// FMI 3.0 platform tuple of `(os, arch)` (as in `std::env::consts`).
pub fn folder3(os: &str, arch: &str) -> Option<&'static str> {
    Some(match (arch, os) {
        ("x86_64", "linux") => "x86_64-linux",
        ("aarch64", "linux") => "aarch64-linux",
        ("x86", "linux") => "x86-linux",
        ("x86_64", "macos") => "x86_64-darwin",
        ("aarch64", "macos") => "aarch64-darwin",
        ("x86", "windows") => "x86-windows",
        ("x86_64", "windows") => "x86_64-windows",
        ("aarch64", "windows") => "aarch64-windows",
        _ => return None,
    })
}

/// The platform folder of FMI `version` for this machine, `None` if the standard names none.
pub fn folder(version: FmiVersion) -> Option<&'static str> {
    let (os, arch) = (std::env::consts::OS, std::env::consts::ARCH);
    match version {
        FmiVersion::Fmi2 => folder2(os, arch),
        FmiVersion::Fmi3 => folder3(os, arch),
    }
}

/// The archive path of the binary of `model_identifier` for this machine
/// (`binaries/<folder>/<modelIdentifier><DLL suffix>`), `None` if [`folder`] is `None`.
pub fn binary_entry(version: FmiVersion, model_identifier: &str) -> Option<String> {
    folder(version).map(|f| format!("binaries/{f}/{model_identifier}{}", std::env::consts::DLL_SUFFIX))
}

/// What [`folder`] would need, for messages: `"<os>/<arch>"` of this machine.
pub fn this_machine() -> String {
    format!("{}/{}", std::env::consts::OS, std::env::consts::ARCH)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_names_the_standard_folders_and_nothing_else() {
        assert_eq!(folder2("linux", "x86_64"), Some("linux64"));
        assert_eq!(folder3("linux", "x86_64"), Some("x86_64-linux"));
        assert_eq!(folder2("windows", "x86"), Some("win32"));
        assert_eq!(folder3("macos", "aarch64"), Some("aarch64-darwin"));
        assert_eq!(folder2("freebsd", "x86_64"), None);
        assert_eq!(folder3("linux", "riscv64"), None);
        if (std::env::consts::OS, std::env::consts::ARCH) == ("linux", "x86_64") {
            assert_eq!(binary_entry(FmiVersion::Fmi2, "m").as_deref(), Some("binaries/linux64/m.so"));
            assert_eq!(binary_entry(FmiVersion::Fmi3, "m").as_deref(), Some("binaries/x86_64-linux/m.so"));
        }
    }
}
