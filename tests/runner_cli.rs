//! `torsion run` as a command: the exit code, the table, the failed assertion's text, a syntax
//! error's file:line:column, and the output folder.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/runner").join(name)
}

fn torsion_run(args: &[&Path], out: &Path) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_torsion")).arg("run").args(args).arg("--out").arg(out).output().unwrap();
    (o.status.success(), String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr))
}

#[test]
fn a_failing_script_makes_torsion_run_exit_non_zero_with_the_assertion_text() {
    let out = tempfile::tempdir().unwrap();
    let (ok, text) = torsion_run(&[&fixture("passing.rhai"), &fixture("failing.rhai")], out.path());
    assert!(!ok, "{text}");
    assert!(text.contains("deliberately failing: final speed above 5 rad/s"), "{text}");
    assert!(text.contains("failing.rhai:8:"), "{text}");
    assert!(text.contains("1 passed, 1 failed"), "{text}");
    assert!(out.path().join("passing/ramp.csv").is_file());
    assert!(out.path().join("passing/speed.svg").is_file());
    assert!(out.path().join("summary.json").is_file());
}

#[test]
fn a_syntax_error_is_reported_with_its_line_and_torsion_run_fails() {
    let out = tempfile::tempdir().unwrap();
    let (ok, text) = torsion_run(&[&fixture("syntax_error.rhai")], out.path());
    assert!(!ok);
    assert!(text.contains("syntax_error.rhai:3:") && text.contains("syntax error"), "{text}");
}

#[test]
fn a_passing_script_exits_zero() {
    let out = tempfile::tempdir().unwrap();
    let (ok, text) = torsion_run(&[&fixture("passing.rhai")], out.path());
    assert!(ok, "{text}");
    assert!(text.contains("1 passed, 0 failed"), "{text}");
}
