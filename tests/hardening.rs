//! Issue 25 (hardening, second round; catalogue in docs/reliability.md section 9): every writer
//! refuses what torsion did not write (a user's file, a FIFO, a device, a folder, a planted
//! symlink) and leaves no `.partial`; every file a description or SSP references obeys one
//! resolver and the script sandbox; FIFOs are refused before they are opened; `simulate` is
//! bounded like a script's run; the messages name the right thing.

#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn torsion(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_torsion")).args(args).current_dir(dir).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// An error: exit 1, one `error:` line, no panic.
fn fails(o: &Output) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{e}{}", String::from_utf8_lossy(&o.stdout));
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(e.matches("error:").count(), 1, "{e}");
    e
}

fn mkfifo(p: &Path) {
    assert!(Command::new("mkfifo").arg(p).status().unwrap().success());
}

/// No `*.partial` anywhere below `dir`.
fn no_partial(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        assert!(!p.to_string_lossy().ends_with(".partial"), "left behind: {}", p.display());
        if e.file_type().unwrap().is_dir() {
            no_partial(&p);
        }
    }
}

/// A sine recorded at h = 1 ms; `extra` instances and connections are appended.
fn desc(extra_instances: &str, extra_record: &str) -> String {
    format!(
        r#"{{"format": "torsion-system", "version": 1, "base_step": 0.001, "stop_time": 0.01,
  "instances": [{{"name": "s", "kind": "Sine"}}{extra_instances}],
  "recording": {{"vars": [{{"path": "s.y", "alias": "y"}}{extra_record}]}}}}"#
    )
}

fn write(p: &Path, text: &str) -> PathBuf {
    std::fs::write(p, text).unwrap();
    p.to_path_buf()
}

#[test]
fn exporters_refuse_what_torsion_did_not_write_and_replace_what_it_did() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(&d.join("user.fmu"), "mine");
    let e = fails(&torsion(&["export-fmu", "Saturation", "--out", "user.fmu"], d));
    assert!(e.contains("user.fmu exists and was not written by torsion") && e.contains("left alone"), "{e}");
    assert_eq!(std::fs::read_to_string(d.join("user.fmu")).unwrap(), "mine");
    // An FMU torsion exported is its own: exported again in place.
    assert!(torsion(&["export-fmu", "Saturation", "--out", "g.fmu"], d).status.success());
    let o = torsion(&["export-fmu", "Saturation", "--set", "hi=2", "--out", "g.fmu"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    mkfifo(&d.join("pipe.fmu"));
    let e = fails(&torsion(&["export-fmu", "Saturation", "--out", "pipe.fmu"], d));
    assert!(e.contains("is a FIFO (named pipe), not a regular file"), "{e}");
    std::os::unix::fs::symlink(d.join("user.fmu"), d.join("link.fmu")).unwrap();
    let e = fails(&torsion(&["export-fmu", "Saturation", "--out", "link.fmu"], d));
    assert!(e.contains("is a symbolic link"), "{e}");
    assert_eq!(std::fs::read_to_string(d.join("user.fmu")).unwrap(), "mine");
    // Run as root, `--out /dev/null` turned the device into a regular file.
    let e = fails(&torsion(&["export-fmu", "Saturation", "--out", "/dev/null"], d));
    assert!(e.contains("/dev/null is a device"), "{e}");
    assert!(!std::fs::metadata("/dev/null").unwrap().is_file());

    let sys = write(&d.join("sys.json"), &desc("", ""));
    let s = sys.to_str().unwrap();
    write(&d.join("user.ssp"), "mine");
    let e = fails(&torsion(&["export-ssp", s, "--out", "user.ssp"], d));
    assert!(e.contains("user.ssp exists and was not written by torsion"), "{e}");
    std::fs::create_dir(d.join("folder")).unwrap();
    let e = fails(&torsion(&["export-ssp", s, "--out", "folder"], d));
    assert!(e.contains("is a folder; give the .ssp file to write"), "{e}");
    let e = fails(&torsion(&["export-ssp", s, "--out", "/dev/null"], d));
    assert!(e.contains("/dev/null is a device"), "{e}");
    assert!(torsion(&["export-ssp", s, "--out", "a.ssp"], d).status.success());
    assert!(torsion(&["export-ssp", s, "--out", "a.ssp"], d).status.success(), "its own SSP is replaced");
    no_partial(d);
}

#[test]
fn simulate_and_merge_write_only_their_own_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sys = write(&d.join("sys.json"), &desc("", ""));
    let s = sys.to_str().unwrap();
    std::fs::create_dir(d.join("o")).unwrap();
    write(&d.join("o/sys.csv"), "user data");
    let e = fails(&torsion(&["simulate", s, "--out", "o"], d));
    assert!(e.contains("o/sys.csv exists and was not written by torsion"), "{e}");
    assert_eq!(std::fs::read_to_string(d.join("o/sys.csv")).unwrap(), "user data");
    // Its own CSV (listed in the folder's manifest) is replaced on the next run.
    assert!(torsion(&["simulate", s, "--out", "p"], d).status.success());
    assert!(torsion(&["simulate", s, "--out", "p"], d).status.success());
    std::os::unix::fs::symlink(d.join("o/sys.csv"), d.join("p/link.csv")).unwrap();
    let e = fails(&torsion(&["simulate", s, "--out", "p", "--name", "link"], d));
    assert!(e.contains("is a symbolic link"), "{e}");
    assert_eq!(std::fs::read_to_string(d.join("o/sys.csv")).unwrap(), "user data");
    // `--out FILE`: named as a file, not "File exists".
    let e = fails(&torsion(&["simulate", s, "--out", "sys.json"], d));
    assert!(e.contains("sys.json is a file, not a folder"), "{e}");
    assert!(!e.contains("File exists"), "{e}");
    let e = fails(&torsion(&["merge", "p", "--out", "p"], d));
    assert!(e.contains("--out p is the shard folder p"), "{e}");
    no_partial(d);
}

#[test]
fn a_symlink_planted_in_the_output_folder_is_not_written_through() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(&d.join("s.rhai"), "let sys = system(0.001);\nsys.add(\"g\", \"Sine\");\nsys.record(\"g.y\", \"y\");\nsys.run(0.01, \"r\");\nassert_true(\"ran\", true);\n");
    let victim = write(&d.join("victim.txt"), "keep");
    std::fs::create_dir_all(d.join("out/s")).unwrap();
    std::os::unix::fs::symlink(&victim, d.join("out/s/r.csv")).unwrap();
    // Even a manifest that lists the link does not make it ours to write through.
    write(&d.join("out/s/.torsion-manifest"), "r.csv\n");
    let o = torsion(&["run", "s.rhai", "--out", "out"], d);
    assert_eq!(o.status.code(), Some(1));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("r.csv is a symbolic link"), "{text}");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    // A planted link as the script's output folder itself.
    std::fs::remove_dir_all(d.join("out/s")).unwrap();
    std::fs::create_dir(d.join("elsewhere")).unwrap();
    std::os::unix::fs::symlink(d.join("elsewhere"), d.join("out/s")).unwrap();
    let o = torsion(&["run", "s.rhai", "--out", "out"], d);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("is a symbolic link, not a folder"), "{text}");
    assert_eq!(std::fs::read_dir(d.join("elsewhere")).unwrap().count(), 0);
    no_partial(d);
}

#[test]
fn every_file_a_description_references_obeys_the_script_sandbox() {
    let dir = tempfile::tempdir().unwrap();
    let (d, outside) = (dir.path().join("scripts"), dir.path().join("outside"));
    std::fs::create_dir_all(d.join("sub")).unwrap();
    std::fs::create_dir_all(&outside).unwrap();
    write(&outside.join("p.csv"), "t,y\n0,1\n1,2\n");
    write(&d.join("sub/p.csv"), "t,y\n0,1\n1,2\n");
    std::os::unix::fs::symlink(outside.join("p.csv"), d.join("sub/link.csv")).unwrap();
    let table = |file: &str| desc(&format!(r#", {{"name": "t", "kind": "Table", "args": {{"file": "{file}"}}}}"#), "");
    let fmu = |path: &str| desc(&format!(r#", {{"name": "f", "kind": "fmu", "path": "{path}"}}"#), "");
    let abs = outside.join("p.csv").display().to_string();
    let cases = [
        ("t_up.json", table("../../outside/p.csv")),
        ("t_abs.json", table(&abs)),
        ("t_link.json", table("link.csv")),
        ("f_up.json", fmu("../../outside/x.fmu")),
        ("f_abs.json", fmu(&outside.join("x.fmu").display().to_string())),
    ];
    std::fs::copy(outside.join("p.csv"), outside.join("x.fmu")).unwrap();
    for (name, text) in &cases {
        write(&d.join("sub").join(name), text);
    }
    // Relative to the description's folder (sub/), like its FMU paths: read.
    write(&d.join("sub/t_ok.json"), &table("p.csv"));
    let mut src = String::from("let ok = load_system(\"sub/t_ok.json\");\nassert_true(\"loaded\", true);\n");
    for (name, _) in &cases {
        src.push_str(&format!("try {{ load_system(\"sub/{name}\"); assert_true(\"{name} refused\", false); }} catch (e) {{ assert_true(\"{name}: \" + e, e.contains(\"outside the folders scripts may read\")); }}\n"));
    }
    write(&d.join("refs.rhai"), &src);
    let o = torsion(&["run", "refs.rhai", "--out", "../o"], &d);
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
    // The CLI (no sandbox) resolves a Table file against the description's folder too.
    let o = torsion(&["simulate", "scripts/sub/t_ok.json", "--out", "o2"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_fifo_is_refused_before_it_is_opened_everywhere_a_file_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    mkfifo(&d.join("p.csv"));
    mkfifo(&d.join("p.json"));
    mkfifo(&d.join("p.fmu"));
    mkfifo(&d.join("p.ssp"));
    for args in [
        vec!["blocks", "--fmu", "p.fmu"],
        vec!["simulate", "p.json"],
        vec!["simulate", "p.ssp"],
        vec!["export-ssp", "p.json", "--out", "x.ssp"],
    ] {
        let e = fails(&torsion(&args, d));
        assert!(e.contains("FIFO (named pipe), not a regular file"), "{args:?}: {e}");
    }
    // A shard table that is a FIFO.
    std::fs::create_dir_all(d.join("s0/st")).unwrap();
    write(
        &d.join("s0/st/t.shard.json"),
        r#"{"format": "torsion-study-shard", "study": "x", "shard": 0, "shards": 1, "rows": 1, "csv": "t.csv"}"#,
    );
    mkfifo(&d.join("s0/st/t.csv"));
    let e = fails(&torsion(&["merge", "s0", "--out", "m"], d));
    assert!(e.contains("FIFO"), "{e}");
    let src = r#"
        try { read_csv("p.csv"); } catch (e) { assert_true("read_csv: " + e, e.contains("FIFO")); }
        try { load_system("p.json"); } catch (e) { assert_true("load_system: " + e, e.contains("FIFO")); }
        try { let s = system(0.001); s.add("t", "Table", #{ file: "p.csv" }); } catch (e) { assert_true("Table: " + e, e.contains("FIFO")); }
        try { let s = system(0.001); s.add_fmu("f", "p.fmu"); } catch (e) { assert_true("add_fmu: " + e, e.contains("FIFO")); }
    "#;
    write(&d.join("f.rhai"), src);
    let o = torsion(&["run", "f.rhai", "--out", "o", "--timeout", "20"], d);
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
    // The script itself.
    mkfifo(&d.join("fifo.rhai"));
    let e = fails(&torsion(&["run", "fifo.rhai", "--out", "o"], d));
    assert!(e.contains("fifo.rhai: it is a FIFO (named pipe), not a regular file"), "{e}");
}

#[test]
fn simulate_is_bounded_like_a_script_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(&d.join("sys.json"), &desc("", ""));
    // 1e15 steps: refused before anything is allocated, the bound in the message.
    let e = fails(&torsion(&["simulate", "sys.json", "--t-end", "1e12"], d));
    assert!(
        e.contains("1e15 base steps") && e.contains("more than the limit of 20000000") && e.contains("--max-steps"),
        "{e}"
    );
    let e = fails(&torsion(&["simulate", "sys.json", "--t-end", "1e14", "--max-steps", "18446744073709551615"], d));
    assert!(e.contains("more than the 9000000000000000 steps the master can count"), "{e}");
    assert!(!e.contains("not on the time grid"), "{e}");
    let e = fails(&torsion(&["simulate", "sys.json", "--t-end", "10", "--max-values", "1000"], d));
    assert!(e.contains("would record 20002 values, more than the limit of 1000"), "{e}");
    let e = fails(&torsion(&["simulate", "sys.json", "--t-end", "10", "--max-output", "5000"], d));
    assert!(e.contains("output limit: the CSV would be more than 5000 bytes"), "{e}");
    assert!(!d.join("out/sys.csv").exists());
    no_partial(d);
}

/// A zip of `entries` (name, bytes), stored.
fn zip_of(entries: &[(&str, &[u8])]) -> Vec<u8> {
    use std::io::Write;
    let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opt = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (n, b) in entries {
        z.start_file(*n, opt).unwrap();
        z.write_all(b).unwrap();
    }
    z.finish().unwrap().into_inner()
}

#[test]
fn fmu_archives_are_bounded_in_entry_size_and_count_before_unpacking() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // An entry declaring 4 GiB in the zip directory (the 4 MB FMU with a 4 GiB entry).
    let mut bytes = zip_of(&[("modelDescription.xml", b"<x/>"), ("big.bin", b"0123456789")]);
    let cd: Vec<usize> = bytes.windows(4).enumerate().filter(|(_, w)| *w == b"PK\x01\x02").map(|(i, _)| i).collect();
    bytes[cd[1] + 24..cd[1] + 28].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
    std::fs::write(d.join("bomb.fmu"), &bytes).unwrap();
    let e = fails(&torsion(&["blocks", "--fmu", "bomb.fmu"], d));
    assert!(
        e.contains(
            "entry 'big.bin' declares 4294967280 bytes uncompressed, more than the limit of 1073741824 bytes per entry"
        ),
        "{e}"
    );
    let names: Vec<String> = (0..10_001).map(|i| format!("f{i}")).collect();
    let many: Vec<(&str, &[u8])> = names.iter().map(|n| (n.as_str(), &b""[..])).collect();
    std::fs::write(d.join("many.fmu"), zip_of(&many)).unwrap();
    let e = fails(&torsion(&["blocks", "--fmu", "many.fmu"], d));
    assert!(e.contains("10001 entries, more than the limit of 10000 entries per FMU"), "{e}");
    let t = std::fs::read(d.join("bomb.fmu")).unwrap();
    std::fs::write(d.join("cut.fmu"), &t[..t.len() / 2]).unwrap();
    let e = fails(&torsion(&["blocks", "--fmu", "cut.fmu"], d));
    assert!(!e.contains("i/o error"), "{e}");
}

#[test]
fn the_time_limit_holds_inside_a_long_native_run_and_stop_times_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let src = "let sys = system(0.000001);\nsys.add(\"s\", \"Sine\");\nsys.record(\"s.y\", \"y\");\nsys.every(1000);\nsys.run(19.0);\nassert_true(\"ran\", true);\n";
    write(&d.join("long.rhai"), src);
    let t = std::time::Instant::now();
    let o = torsion(&["run", "long.rhai", "--out", "o", "--timeout", "1"], d);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("long.rhai:5:") && text.contains("script exceeded the time limit (1 s"), "{text}");
    assert!(t.elapsed().as_secs_f64() < 30.0, "{:?}", t.elapsed());
    write(&d.join("sys.json"), &desc("", ""));
    let e = fails(&torsion(&["export-ssp", "sys.json", "--t-end", "nan", "--out", "x.ssp"], d));
    assert!(e.contains("stop time NaN s: must be finite and after the start time"), "{e}");
    assert!(!d.join("x.ssp").exists());
}
