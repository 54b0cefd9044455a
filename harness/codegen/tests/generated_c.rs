//! The generated crates built for real (cargo, then gcc with `-ffp-contract=off`) and run from C:
//!
//! - `--only ctrl`: the m-IPD controller of the bench, driven by the inputs `r`, `y` the
//!   interpreted master recorded at every sample, gives the library block's `u`, `u_unsat`,
//!   `at_limit` bit for bit (the run hits the torque limit with back-calculation anti-windup and
//!   has a load step, so the limit, the anti-windup and both controller states are exercised);
//! - the whole bench system (reference, controller, encoder, two-mass plant, load step), stepped
//!   from C, gives every recorded column of the interpreted run bit for bit;
//! - both static libraries are built without std (`#![no_std]`, the vendored kernels with `libm`
//!   only) and hold no symbol of Rust's std;
//! - with the Cortex-M4F target installed (`rustup target add thumbv7em-none-eabihf`), the
//!   controller's crate builds for it as it is (`cargo build --release --target ...`): a static
//!   library of ARM objects without std (skipped with a note when the target is missing).
//!
//! Cost: two release builds of small crates (the vendored kernels and `libm` each time) into one
//! shared target folder (`$CARGO_TARGET_DIR/codegen-tests`) and two gcc runs: about 14 s wall
//! when cold, 4 s when warm (2-core machine under load).

use std::path::{Path, PathBuf};
use std::process::Command;
use torsion_design::Controller;
use torsion_experiments::{design, Experiment};
use torsion_master::{Record, SystemDesc};

fn target_dir() -> PathBuf {
    let base = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    base.join("codegen-tests")
}

/// `cargo build --release` of the crate in `dir` without std; the static library's path.
fn build(dir: &Path, name: &str) -> PathBuf {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let target = target_dir();
    let out = Command::new(cargo)
        .args(["build", "--release", "--offline", "--quiet", "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&target)
        .env_remove("RUSTFLAGS")
        .output()
        .expect("cargo runs");
    assert!(out.status.success(), "cargo build of torsion_{name}: {}", String::from_utf8_lossy(&out.stderr));
    let lib = target.join("release").join(format!("libtorsion_{name}.a"));
    assert!(lib.is_file(), "{} was built", lib.display());
    lib
}

/// A microcontroller target (Cortex-M4F) for the firmware build.
const FIRMWARE: &str = "thumbv7em-none-eabihf";

/// `cargo build --release --target FIRMWARE` of the crate in `dir` when rustup has the target
/// installed (`rustup target add thumbv7em-none-eabihf`): the static library, whose objects must
/// be ARM (EM_ARM = 40 in each ELF member's header); `None` without the target.
fn build_firmware(dir: &Path, name: &str) -> Option<PathBuf> {
    let installed = Command::new("rustup").args(["target", "list", "--installed"]).output().ok()?;
    if !String::from_utf8_lossy(&installed.stdout).lines().any(|l| l.trim() == FIRMWARE) {
        eprintln!("{FIRMWARE} is not installed: the firmware build is skipped (rustup target add {FIRMWARE})");
        return None;
    }
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let target = target_dir();
    let out = Command::new(cargo)
        .args(["build", "--release", "--offline", "--quiet", "--target", FIRMWARE, "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&target)
        .env_remove("RUSTFLAGS")
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo build --target {FIRMWARE} of torsion_{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lib = target.join(FIRMWARE).join("release").join(format!("libtorsion_{name}.a"));
    assert!(lib.is_file(), "{} was built", lib.display());
    Some(lib)
}

/// The machine field of every ELF object in an `ar` archive.
fn elf_machines(lib: &Path) -> Vec<u16> {
    let bytes = std::fs::read(lib).unwrap();
    assert!(bytes.starts_with(b"!<arch>\n"), "{} is an ar archive", lib.display());
    let mut at = 8;
    let mut machines = Vec::new();
    while at + 60 <= bytes.len() {
        let size: usize = std::str::from_utf8(&bytes[at + 48..at + 58]).unwrap().trim().parse().unwrap();
        let body = &bytes[at + 60..at + 60 + size];
        if body.starts_with(b"\x7fELF") {
            machines.push(u16::from_le_bytes([body[18], body[19]]));
        }
        at += 60 + size + size % 2;
    }
    machines
}

/// No symbol of Rust's std in the static library (legacy and v0 mangling).
fn assert_no_std(lib: &Path) {
    let out = Command::new("nm").arg("-C").arg(lib).output().expect("nm runs");
    let text = String::from_utf8_lossy(&out.stdout);
    let std_syms: Vec<&str> = text.lines().filter(|l| l.contains(" std::") || l.contains("<std::")).take(5).collect();
    assert!(std_syms.is_empty(), "{}: symbols of std: {std_syms:?}", lib.display());
    assert!(text.contains("torsion_"), "{}: the C functions are there", lib.display());
}

const DRIVER: &str = r#"
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "torsion_NAME.h"
#define NIN (sizeof(torsion_NAME_in) / sizeof(double))
#define NOUT (sizeof(torsion_NAME_out) / sizeof(double))
/* argv[1]: steps; argv[2]: NIN hex words (f64 bits) per step. Prints NOUT hex words per step. */
int main(int argc, char **argv) {
    static torsion_NAME_state s;
    torsion_NAME_in in;
    torsion_NAME_out out;
    double iv[NIN], ov[NOUT];
    long steps = atol(argv[1]);
    FILE *f = fopen(argv[2], "r");
    if (argc < 3 || f == NULL) return 2;
    torsion_NAME_init(&s);
    for (long k = 0; k < steps; k++) {
        for (size_t i = 0; i < NIN; i++) {
            uint64_t b;
            if (fscanf(f, "%" SCNx64, &b) != 1) return 3;
            memcpy(&iv[i], &b, sizeof b);
        }
        memcpy(&in, iv, sizeof in);
        torsion_NAME_step(&s, &in, &out);
        memcpy(ov, &out, sizeof out);
        for (size_t j = 0; j < NOUT; j++) {
            uint64_t b;
            memcpy(&b, &ov[j], sizeof b);
            printf("%016" PRIx64 "%c", b, j + 1 < NOUT ? ' ' : '\n');
        }
    }
    return 0;
}
"#;

/// Build the driver against `lib` and run it for `inputs.len()` steps; the outputs per step.
fn run_c(dir: &Path, name: &str, lib: &Path, inputs: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let src = dir.join("driver.c");
    std::fs::write(&src, DRIVER.replace("NAME", name)).unwrap();
    let exe = dir.join("driver");
    let out = Command::new("gcc")
        .args(["-std=c11", "-O2", "-ffp-contract=off", "-Wall", "-Werror", "-I"])
        .arg(dir.join("include"))
        .arg(&src)
        .arg(lib)
        .arg("-o")
        .arg(&exe)
        .output()
        .expect("gcc runs");
    assert!(out.status.success(), "gcc: {}", String::from_utf8_lossy(&out.stderr));
    let words: String =
        inputs.iter().map(|row| row.iter().map(|x| format!("{:016x}\n", x.to_bits())).collect::<String>()).collect();
    let input = dir.join("inputs.txt");
    std::fs::write(&input, words).unwrap();
    let out = Command::new(&exe).arg(inputs.len().to_string()).arg(&input).output().expect("driver runs");
    assert!(out.status.success(), "driver: {:?}", out.status);
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.split(' ').map(|w| f64::from_bits(u64::from_str_radix(w, 16).unwrap())).collect())
        .collect()
}

/// The bench of 000 Sec. IV under m-IPD control with a reference step into the torque limit,
/// back-calculation anti-windup and a load-torque step.
fn bench() -> SystemDesc {
    let p = torsion_experiments::bench::BenchParams::paper(0, 5).unwrap();
    let g = design::cra(&p, Controller::Mipd).unwrap().gains;
    let mut e = Experiment::new(p, Controller::Mipd, g);
    e.step = 300.0; // peak command ≈ 5 N.m against the ±3.84 N.m limit
    e.load_torque = 1.0;
    e.t_load = 1.5;
    let mut d = e.desc().unwrap();
    d.set_param("ctrl.aw", 2.0).unwrap();
    d.set_param("ctrl.Kaw", 100.0).unwrap();
    for (path, alias) in [
        ("ctrl.r", "r"),
        ("ctrl.y", "y"),
        ("ctrl.at_limit", "at_limit"),
        ("plant.phi_m", "phi_m"),
        ("ctrl.i_term", "i"),
    ] {
        d.recording.vars.push(Record { path: path.into(), alias: alias.into() });
    }
    d
}

const STEPS: usize = 3000;

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn the_generated_c_controller_and_system_equal_the_interpreted_run_bit_for_bit() {
    let d = bench();
    let sim = d.simulate(STEPS as f64 * d.base_step, |_| {}).unwrap();
    let rec = &sim.recorder;
    let col = |a: &str| rec.series(a).unwrap_or_else(|| panic!("column {a}"))[..STEPS].to_vec();
    let at_limit = col("at_limit");
    let peak = col("tau_cmd").iter().fold(0.0f64, |m, x| m.max(*x));
    assert!(at_limit.iter().any(|&a| a > 0.0), "the run reaches the upper torque limit: peak command {peak} N.m");
    assert!(at_limit.iter().filter(|&&a| a == 0.0).count() > STEPS / 2, "and leaves it");

    // --only ctrl, driven by the recorded r and y
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ctrl");
    let g = torsion_codegen::generate(&d, "bench", Some("ctrl")).unwrap();
    assert_eq!(g.name, "ctrl");
    g.write(&dir).unwrap();
    let header = std::fs::read_to_string(dir.join("include/torsion_ctrl.h")).unwrap();
    for decl in [
        "typedef struct torsion_ctrl_in {\n    double r;",
        "    double y;",
        "typedef struct torsion_ctrl_out {\n    double u;",
        "    double u_unsat;",
        "    double at_limit;",
        "void torsion_ctrl_init(torsion_ctrl_state *s);",
        "void torsion_ctrl_step(torsion_ctrl_state *s, const torsion_ctrl_in *in, torsion_ctrl_out *out);",
    ] {
        assert!(header.contains(decl), "header declares {decl:?}:\n{header}");
    }
    let lib = build(&dir, "ctrl");
    assert_no_std(&lib);
    if let Some(fw) = build_firmware(&dir, "ctrl") {
        let m = elf_machines(&fw);
        assert!(!m.is_empty() && m.iter().all(|&m| m == 40), "{}: every object is ARM (40): {m:?}", fw.display());
        assert_no_std(&fw);
    }
    let (r, y) = (col("r"), col("y"));
    let inputs: Vec<Vec<f64>> = r.iter().zip(&y).map(|(&r, &y)| vec![r, y]).collect();
    let got = run_c(&dir, "ctrl", &lib, &inputs);
    assert_eq!(got.len(), STEPS);
    for (j, alias) in ["tau", "tau_cmd", "at_limit"].iter().enumerate() {
        let c: Vec<f64> = got.iter().map(|row| row[j]).collect();
        let want = col(alias);
        let first = bits(&c).iter().zip(bits(&want)).position(|(a, b)| *a != b);
        assert_eq!(first, None, "ctrl {alias}: first difference at sample {first:?}");
    }

    // the whole system, stepped from C
    let dir = tmp.path().join("bench");
    let g = torsion_codegen::generate(&d, "bench", None).unwrap();
    assert!(g.lowered.ins.is_empty(), "every input of the bench is connected: {:?}", g.lowered.ins);
    g.write(&dir).unwrap();
    let lib = build(&dir, "bench");
    assert_no_std(&lib);
    let got = run_c(&dir, "bench", &lib, &vec![vec![0.0]; STEPS]);
    let aliases: Vec<&str> = rec.aliases().collect();
    assert_eq!(got[0].len(), aliases.len());
    for (j, alias) in aliases.iter().enumerate() {
        let c: Vec<f64> = got.iter().map(|row| row[j]).collect();
        let first = bits(&c).iter().zip(bits(&col(alias))).position(|(a, b)| *a != b);
        assert_eq!(first, None, "bench column {alias}: first difference at step {first:?}");
    }
}
