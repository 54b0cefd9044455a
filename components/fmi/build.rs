//! Build tag of the FMU binary: a hash of every source file that the cdylib is
//! compiled from (this crate, torsion-core, torsion-blocks). The exporter (the
//! rlib half of the same compilation) only packs a `libtorsion_fmi.so` whose
//! bytes contain the same tag, so a stale binary is never shipped (see
//! `src/binary.rs`).

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs" || x == "toml") {
            out.push(p);
        }
    }
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let dirs = [root.join("src"), root.join("../core/src"), root.join("../blocks/src")];
    let mut all = vec![root.join("Cargo.toml"), root.join("../core/Cargo.toml"), root.join("../blocks/Cargo.toml")];
    for d in &dirs {
        println!("cargo:rerun-if-changed={}", d.display());
        files(d, &mut all);
    }
    for f in &all[..3] {
        println!("cargo:rerun-if-changed={}", f.display());
    }
    println!("cargo:rerun-if-changed=build.rs");
    all.sort();
    // 64-bit FNV-1a over (relative path, NUL, content, NUL) of every file.
    let mut h = torsion_core::hash::Fnv1a64::new();
    let mut eat = |b: &[u8]| h = h.update(b);
    for f in &all {
        let rel = f.strip_prefix(&root).unwrap_or(f);
        eat(rel.to_string_lossy().as_bytes());
        eat(&[0]);
        eat(&std::fs::read(f).unwrap_or_default());
        eat(&[0]);
    }
    println!("cargo:rustc-env=TORSION_FMI_SOURCE_HASH={:016x}", h.finish());
}
