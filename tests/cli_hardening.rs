//! The CLI on ordinary bad conditions (issue 14, classes 2, 3, 5, 7; catalogue in
//! docs/reliability.md): a full or closed stdout in every subcommand, bounded and negative numeric
//! options, duplicates, each cause printed once, `export-fmu --out` onto a folder, a script given
//! as a bare file name.

use std::path::Path;
use std::process::{Command, Output, Stdio};

fn torsion(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_torsion")).args(args).current_dir(dir).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_script_given_as_a_bare_file_name_reads_its_data() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("data.csv"), "x,y\n1,2\n").unwrap();
    std::fs::write(dir.path().join("rd.rhai"), "let t = read_csv(\"data.csv\");\nassert_true(\"y\", t.y[0] == 2.0);\n")
        .unwrap();
    let o = torsion(&["run", "rd.rhai", "--out", "o"], dir.path());
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_is_one_clear_error_in_every_subcommand() {
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/runner/passing.rhai");
    let script = script.to_str().unwrap();
    for args in [
        vec!["blocks"],
        vec!["blocks", "TwoMass"],
        vec!["run", script, "--out", "o"],
        vec!["demo", "--out", "d"],
        vec!["sweep", "--runs", "2", "--threads", "1", "--t-end", "0.2"],
    ] {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_torsion"))
            .args(&args)
            .current_dir(dir.path())
            .stdout(full)
            .output()
            .unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{args:?}: {e}");
        assert_eq!(e.matches("No space left on device").count(), 1, "{args:?}: {e}");
    }
}

#[test]
fn a_closed_stdout_ends_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_torsion"))
        .arg("blocks")
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{e}");
    assert!(e.is_empty(), "{e}");
}

#[test]
fn numeric_options_are_bounded_and_negative_values_are_values() {
    let dir = tempfile::tempdir().unwrap();
    for (args, want) in [
        (vec!["sweep", "--t-end", "-1"], "-1 is out of range; allowed: (0, 100] s"),
        (vec!["sweep", "--t-end", "1e12"], "1e12 is out of range; allowed: (0, 100] s"),
        (vec!["sweep", "--threads", "100000"], "100000 is out of range; allowed: an integer in [1, 256]"),
        (vec!["sweep", "--runs", "1000000000"], "allowed: an integer in [1, 100000]"),
        (vec!["sweep", "--q-min", "-0.5"], "allowed: [0.01, 0.99]"),
        (vec!["run", "--timeout", "-5"], "allowed: (0, 86400] s"),
        (vec!["run", "--max-output", "0"], "allowed: an integer in [1, 1099511627776]"),
        (vec!["run", "--max-runs", "-1"], "not an integer in [1, 1000000]"),
        (vec!["run", "--max-memory", "1000"], "allowed: an integer in [16777216, 1099511627776]"),
    ] {
        let o = torsion(&args, dir.path());
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(want), "{args:?}: {e}");
        assert!(!e.contains("unexpected argument"), "{args:?}: {e}");
    }
}

#[test]
fn duplicates_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (args, want) in [
        (vec!["sweep", "--controllers", "ip,ip"], "--controllers: 'ip' is given more than once"),
        (vec!["sweep", "--controllers", "mip,m-ip"], "is given more than once"),
        (vec!["sweep", "--q-min", "0.8", "--q-max", "0.2"], "need q-min <= q-max"),
        (
            vec!["export-fmu", "TwoMass", "--set", "Jm=1e-3", "--set", "Jm=2e-3", "--out", "x.fmu"],
            "'Jm' is given more than once",
        ),
    ] {
        let o = torsion(&args, dir.path());
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
        assert_eq!(e.matches(want).count(), 1, "{args:?}: {e}");
    }
}

#[test]
fn each_cause_is_printed_once() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.rhai"), "assert_true(\"ok\", true);").unwrap();
    let o = torsion(&["run", "s.rhai", "--out", "/proc/x/y"], dir.path());
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert_eq!(e.matches("No such file or directory").count(), 1, "{e}");
    let o = torsion(&["export-fmu", "Table", "--out", "t.fmu"], dir.path());
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert_eq!(e.matches("exactly one structural argument").count(), 1, "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
}

#[test]
fn export_fmu_onto_a_folder_is_refused_without_leftovers() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("f")).unwrap();
    let o = torsion(&["export-fmu", "TwoMass", "--out", "f"], dir.path());
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("--out f: is a folder"), "{e}");
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, vec![std::ffi::OsString::from("f")]);
    assert_eq!(std::fs::read_dir(dir.path().join("f")).unwrap().count(), 0);
}

/// The memory limit of `torsion run` (the binary counts its heap): filling an array costs
/// O(n) — a million pushes finish long before the 60 s time limit, where rhai's per-value
/// size check made them O(n²) (about 700 s) — and growth that the operation limit cannot
/// see (each `push` of an array copies it) stops at `--max-memory` with the script's line.
#[test]
fn scripts_are_bounded_by_heap_bytes_at_a_linear_cost() {
    let dir = tempfile::tempdir().unwrap();
    let fill = "let a = [];\nfor i in 0..1000000 { a.push(i); }\nassert_true(\"1e6 items\", a.len() == 1000000);\n";
    std::fs::write(dir.path().join("fill.rhai"), fill).unwrap();
    let o = torsion(&["run", "fill.rhai", "--out", "o1", "--timeout", "60"], dir.path());
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
    let grow = "let b = [];\nfor i in 0..1000 { b.push(i); }\nlet a = [];\nloop { a.push(b); }\n";
    std::fs::write(dir.path().join("grow.rhai"), grow).unwrap();
    let o = torsion(&["run", "grow.rhai", "--out", "o2", "--max-memory", "100000000"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    let summary = std::fs::read_to_string(dir.path().join("o2/summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let e = &v["scripts"][0]["error"];
    let m = e["message"].as_str().unwrap();
    assert_eq!(e["line"], 4, "{m}");
    assert!(
        m.contains("memory limit") && m.contains("the limit is 100000000 bytes") && m.contains("--max-memory"),
        "{m}"
    );
    let added: u64 = m.split(" bytes of heap").next().unwrap().rsplit('(').next().unwrap().parse().unwrap();
    assert!((100_000_000..150_000_000).contains(&added), "stopped within one operation of the limit: {m}");
}

/// `--allow-read` of a folder that does not exist, or the same folder twice: one error each,
/// before any script runs (exit 1, no output folder).
#[test]
fn allow_read_needs_an_existing_folder_once() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.rhai"), "let x = 1;\n").unwrap();
    std::fs::create_dir(dir.path().join("data")).unwrap();
    for (args, want) in [
        (vec!["run", "s.rhai", "--out", "o", "--allow-read", "nope"], "--allow-read nope: not an existing folder"),
        (
            vec!["run", "s.rhai", "--out", "o", "--allow-read", "data", "--allow-read", "data"],
            "--allow-read: 'data' is given more than once",
        ),
    ] {
        let o = torsion(&args, dir.path());
        let e = stderr(&o);
        assert!(!o.status.success() && e.matches(want).count() == 1, "{args:?}: {e}");
        assert!(!dir.path().join("o").exists(), "{args:?}: an output folder was made");
    }
}

/// Two scripts with the same file stem (in different folders) write to `out/<stem>/` and
/// `out/<stem>_2/` (the documented suffix), neither overwriting the other.
#[test]
fn scripts_with_the_same_stem_get_numbered_output_folders() {
    let dir = tempfile::tempdir().unwrap();
    for (sub, v) in [("a", 1.0), ("b", 2.0)] {
        std::fs::create_dir(dir.path().join(sub)).unwrap();
        let src = format!("write_csv(\"t\", [\"x\"], [[{v:?}]]);\nassert_true(\"ok\", true);\n");
        std::fs::write(dir.path().join(sub).join("same.rhai"), src).unwrap();
    }
    let o = torsion(&["run", "a/same.rhai", "b/same.rhai", "--out", "o"], dir.path());
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
    let read = |p: &str| std::fs::read_to_string(dir.path().join(p)).unwrap();
    assert!(read("o/same/t.csv").contains('1') && read("o/same_2/t.csv").contains('2'));
}
