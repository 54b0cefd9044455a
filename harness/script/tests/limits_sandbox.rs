//! Runaway scripts, the output budget, user files and the read sandbox (issue 14, classes 1–3;
//! the catalogue is docs/reliability.md). Each test fails without the limit or check it names.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use torsion_script::{run_all, run_script, run_script_with, Limits, RunnerOptions, ScriptReport, Status};

/// A one-instance system that records one variable: `sys.run(t, name)` writes a small CSV.
const SYS: &str = r#"let sys = system(1e-3);
sys.add("src", "Constant", #{ value: 0.5 });
sys.record("src.y", "y");
"#;

fn script(dir: &Path, name: &str, src: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, src).unwrap();
    p
}

fn run_with(src: &str, limits: &Limits) -> (ScriptReport, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let p = script(dir.path(), "s.rhai", src);
    let r = run_script(&p, &dir.path().join("out"), limits, false);
    (r, dir)
}

/// The script's error: (line, message); it must be an error with a place.
fn error_of(r: &ScriptReport) -> (usize, String) {
    assert_eq!(r.status, Status::Error, "{r:?}");
    let e = r.error.clone().unwrap();
    assert!(e.line > 0 && e.column > 0, "{e:?}");
    (e.line, e.message)
}

fn short(timeout_ms: u64) -> Limits {
    // no operation limit: only the wall-time limit can stop a runaway loop
    let engine = torsion_script::api::EngineLimits { max_operations: 0, ..Default::default() };
    Limits { engine, timeout: Duration::from_millis(timeout_ms), ..Default::default() }
}

#[test]
fn an_endless_loop_stops_at_the_time_limit_with_its_place() {
    let t = Instant::now();
    let (r, _d) = run_with("let x = 0;\nloop { x += 1; }", &short(300));
    let (line, m) = error_of(&r);
    assert_eq!(line, 2);
    assert!(m.contains("time limit") && m.contains("0.3 s") && m.contains("--timeout"), "{m}");
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
}

#[test]
fn pushing_into_an_array_forever_stops_at_the_time_limit() {
    // rhai checks an array's size after each push by walking it (quadratic filling, docs/reliability.md):
    // the wall-time limit bounds it long before the array size limit is reached.
    let t = Instant::now();
    let (r, _d) = run_with("let a = [];\nloop { a.push(1); }", &short(500));
    let (line, m) = error_of(&r);
    assert_eq!(line, 2);
    assert!(m.contains("time limit"), "{m}");
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
}

#[test]
fn string_array_and_map_sizes_are_limited_by_name() {
    let mut l = Limits::default();
    l.engine.max_array_size = 1000;
    l.engine.max_map_size = 100;
    for (src, want) in [
        ("let s = \"x\";\nloop { s += s; }", "string size limit (1048576 bytes)"),
        ("let a = [];\nloop { a.push(1); }", "array size limit (1000 items"),
        (
            "let m = #{};\nlet i = 0;\nloop { let n = #{}; n[`k${i}`] = i; m += n; i += 1; }",
            "map size limit (100 entries)",
        ),
    ] {
        let (r, _d) = run_with(src, &l);
        let (line, m) = error_of(&r);
        assert!(line >= 2, "{src}: {m}");
        assert!(m.contains(want), "{src}: {m}");
    }
}

#[test]
fn the_log_is_capped_with_a_note() {
    let l = Limits { max_log_bytes: 10_000, ..Default::default() };
    let (r, d) = run_with("let s = \"0123456789\";\nfor i in 0..5000 { print(s); }\nassert_true(\"done\", true);", &l);
    assert_eq!(r.status, Status::Pass, "{r:?}");
    let log = std::fs::read_to_string(d.path().join("out/log.txt")).unwrap();
    assert!(log.len() < 10_100, "{}", log.len());
    assert!(log.contains("[log truncated: the log limit is 10000 bytes]"), "{}", &log[log.len() - 80..]);
}

#[test]
fn assertions_and_their_text_are_bounded() {
    let l = Limits { max_records: 10, ..Default::default() };
    let (r, _d) = run_with("for i in 0..100 {\n  assert_true(\"x\", true);\n}", &l);
    let (line, m) = error_of(&r);
    assert_eq!(line, 2);
    assert!(m.contains("assertion limit") && m.contains("10"), "{m}");
    let (r, _d) = run_with("let s = \"x\";\nfor i in 0..19 { s += s; }\nassert_true(s, true);", &Limits::default());
    assert_eq!(r.status, Status::Pass);
    assert_eq!(r.assertions[0].text.chars().count(), 1003, "cut at 1000 characters and '...'");
}

#[test]
fn runs_in_a_loop_stop_at_the_output_budget() {
    let l = Limits { max_output_bytes: 20_000, ..Default::default() };
    let (r, d) = run_with(&format!("{SYS}let k = 0;\nloop {{ sys.run(0.1, `r${{k}}`); k += 1; }}"), &l);
    let (line, m) = error_of(&r);
    assert_eq!(line, 5);
    assert!(m.contains("output limit") && m.contains("20000 bytes") && m.contains("--max-output"), "{m}");
    let total: u64 =
        std::fs::read_dir(d.path().join("out")).unwrap().map(|e| e.unwrap().metadata().unwrap().len()).sum();
    assert!(total < 25_000, "{total}");
    // and the number of output files
    let l = Limits { max_runs: 3, ..Default::default() };
    let (r, _d) = run_with(&format!("{SYS}let k = 0;\nloop {{ sys.run(0.01, `r${{k}}`); k += 1; }}"), &l);
    let (_, m) = error_of(&r);
    assert!(m.contains("output limit") && m.contains("already wrote 3 files"), "{m}");
}

#[test]
fn the_next_script_runs_after_one_hits_a_limit() {
    let dir = tempfile::tempdir().unwrap();
    let a = script(dir.path(), "a_runaway.rhai", "loop { }");
    let b = script(dir.path(), "b_fine.rhai", "assert_true(\"ok\", true);");
    let out = tempfile::tempdir().unwrap();
    let opts = RunnerOptions {
        paths: vec![a, b],
        out: out.path().join("o"),
        filter: None,
        limits: short(200),
        progress: false,
        allow_read: vec![],
    };
    let s = run_all(&opts).unwrap();
    assert_eq!(s.scripts[0].status, Status::Error);
    assert!(s.scripts[0].error.as_ref().unwrap().message.contains("time limit"));
    assert_eq!(s.scripts[1].status, Status::Pass);
}

#[test]
fn duplicate_run_names_are_an_error_and_keep_the_first_file() {
    let (r, d) =
        run_with(&format!("{SYS}sys.run(0.01, \"a\");\nsys.every(2);\nsys.run(0.02, \"a\");"), &Limits::default());
    let (line, m) = error_of(&r);
    assert_eq!(line, 6);
    assert!(m.contains("already wrote") && m.contains("a.csv") && m.contains("unique"), "{m}");
    let csv = std::fs::read_to_string(d.path().join("out/a.csv")).unwrap();
    assert_eq!(csv.lines().count(), 12, "the first run's 11 rows and header: {csv}");
}

#[test]
fn the_runner_removes_only_the_files_it_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("mine.csv"), "user data").unwrap();
    std::fs::write(out.join("mine.svg"), "user figure").unwrap();
    let first = script(dir.path(), "s.rhai", &format!("{SYS}sys.run(0.01, \"a\");\nassert_true(\"ok\", true);"));
    assert_eq!(run_script(&first, &out, &Limits::default(), false).status, Status::Pass);
    assert!(out.join("a.csv").exists());
    let second = script(dir.path(), "s.rhai", &format!("{SYS}sys.run(0.01, \"b\");\nassert_true(\"ok\", true);"));
    assert_eq!(run_script(&second, &out, &Limits::default(), false).status, Status::Pass);
    assert!(!out.join("a.csv").exists(), "the first run's output is removed (it is in the manifest)");
    assert!(out.join("b.csv").exists());
    assert_eq!(std::fs::read_to_string(out.join("mine.csv")).unwrap(), "user data");
    assert_eq!(std::fs::read_to_string(out.join("mine.svg")).unwrap(), "user figure");
    // a run named like a user's file: an error, the file untouched
    let third = script(dir.path(), "s.rhai", &format!("{SYS}sys.run(0.01, \"mine\");\nassert_true(\"ok\", true);"));
    let r = run_script(&third, &out, &Limits::default(), false);
    let (line, m) = error_of(&r);
    assert_eq!(line, 4);
    assert!(m.contains("was not written by torsion") && m.contains("mine.csv"), "{m}");
    assert_eq!(std::fs::read_to_string(out.join("mine.csv")).unwrap(), "user data");
}

#[test]
fn an_output_folder_holding_the_scripts_or_their_data_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scripts = dir.path().join("scripts");
    std::fs::create_dir_all(&scripts).unwrap();
    let s = script(&scripts, "s.rhai", "assert_true(\"ok\", true);");
    let data = tempfile::tempdir().unwrap();
    let base = RunnerOptions {
        paths: vec![s],
        out: dir.path().to_path_buf(),
        filter: None,
        limits: Limits::default(),
        progress: false,
        allow_read: vec![],
    };
    let e = run_all(&base).unwrap_err().to_string();
    assert!(e.contains("--out") && e.contains("contains the folder of script"), "{e}");
    let e = run_all(&RunnerOptions {
        out: data.path().to_path_buf(),
        allow_read: vec![data.path().join("sub")],
        ..base.clone()
    });
    // the --allow-read folder does not exist: nothing to protect, but an existing one is
    assert!(e.is_ok(), "{e:?}");
    std::fs::create_dir_all(data.path().join("sub")).unwrap();
    std::fs::remove_file(data.path().join("summary.json")).unwrap();
    let e =
        run_all(&RunnerOptions { out: data.path().to_path_buf(), allow_read: vec![data.path().join("sub")], ..base })
            .unwrap_err()
            .to_string();
    assert!(e.contains("contains the --allow-read folder"), "{e}");
}

#[test]
fn a_summary_json_the_runner_did_not_write_is_not_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let s = script(dir.path(), "s.rhai", "assert_true(\"ok\", true);");
    let out = tempfile::tempdir().unwrap();
    std::fs::write(out.path().join("summary.json"), "mine").unwrap();
    let opts = RunnerOptions {
        paths: vec![s],
        out: out.path().to_path_buf(),
        filter: None,
        limits: Limits::default(),
        progress: false,
        allow_read: vec![],
    };
    let e = run_all(&opts).unwrap_err().to_string();
    assert!(e.contains("summary.json exists and was not written by torsion"), "{e}");
    assert_eq!(std::fs::read_to_string(out.path().join("summary.json")).unwrap(), "mine");
    std::fs::remove_file(out.path().join("summary.json")).unwrap();
    run_all(&opts).unwrap();
    run_all(&opts).expect("its own summary.json is overwritten");
}

fn table_script(file: &str) -> String {
    format!(
        "let sys = system(0.1);\nsys.add(\"t\", \"Table\", #{{ file: \"{file}\" }});\nsys.record(\"t.y\", \"y\");\nlet r = sys.run(1.0);\nassert_near(\"y(1)\", r[\"y\"].last(), 2.0, 1e-12);"
    )
}

#[test]
fn table_files_are_read_relative_to_the_script_and_only_inside_its_folder() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("scripts");
    let outside = root.path().join("data");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(dir.join("sub/p.csv"), "t,y\n0,0\n1,2\n").unwrap();
    std::fs::write(outside.join("p.csv"), "t,y\n0,0\n1,2\n").unwrap();
    let out = root.path().join("out");
    let run = |src: &str, allow: &[PathBuf]| {
        let p = script(&dir, "s.rhai", src);
        run_script_with(&p, &out, &Limits::default(), false, allow)
    };
    // relative to the script's folder, not the working directory
    let r = run(&table_script("sub/p.csv"), &[]);
    assert_eq!(r.status, Status::Pass, "{r:?}");
    // `..`, absolute paths and symlinks out of the folder are refused, naming the way to allow
    let abs = outside.join("p.csv").display().to_string();
    #[cfg(unix)]
    std::os::unix::fs::symlink(outside.join("p.csv"), dir.join("link.csv")).unwrap();
    for file in ["../data/p.csv", abs.as_str(), "link.csv", "sub/../../data/p.csv"] {
        if file == "link.csv" && !cfg!(unix) {
            continue;
        }
        let r = run(&table_script(file), &[]);
        let (line, m) = error_of(&r);
        assert_eq!(line, 2, "{file}");
        assert!(m.contains("outside the folders scripts may read") && m.contains("--allow-read DIR"), "{file}: {m}");
    }
    // --allow-read widens it
    let r = run(&table_script("../data/p.csv"), std::slice::from_ref(&outside));
    assert_eq!(r.status, Status::Pass, "{r:?}");
    // read_csv the same way
    let r = run("let t = read_csv(\"../data/p.csv\");\nassert_true(\"read\", t.y[1] == 2.0);", &[]);
    let (line, m) = error_of(&r);
    assert_eq!(line, 1);
    assert!(m.contains("--allow-read"), "{m}");
    let r = run("let t = read_csv(\"../data/p.csv\");\nassert_true(\"read\", t.y[1] == 2.0);", &[outside]);
    assert_eq!(r.status, Status::Pass, "{r:?}");
}

/// A file past the read limit is refused before it is read, by `read_csv` and by a `Table`'s
/// `file` (the file is sparse: it costs no disk and would take seconds to parse).
#[test]
fn a_file_past_the_read_limit_is_refused_before_reading() {
    let dir = tempfile::tempdir().unwrap();
    let big = std::fs::File::create(dir.path().join("big.csv")).unwrap();
    big.set_len(torsion_script::MAX_READ_BYTES + 1).unwrap();
    drop(big);
    for (line, src) in [
        (1, "let t = read_csv(\"big.csv\");"),
        (2, "let sys = system(1e-3);\nsys.add(\"tab\", \"Table\", #{ file: \"big.csv\" });"),
    ] {
        let p = script(dir.path(), "s.rhai", src);
        let t = Instant::now();
        let r = run_script(&p, &dir.path().join("out"), &Limits::default(), false);
        let (l, m) = error_of(&r);
        assert_eq!(l, line, "{m}");
        assert!(m.contains("'big.csv' has 268435457 bytes, more than the read limit of 268435456 bytes"), "{m}");
        assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    }
}
