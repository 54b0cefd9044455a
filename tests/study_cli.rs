//! `torsion run --threads/--shard` and `torsion merge` as commands: the same tables whatever the
//! threads and shards (also from the Slurm and Indexed Job variables), and clear errors.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/study").join(name)
}

fn torsion(args: &[&str], env: &[(&str, &str)]) -> (bool, String) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_torsion"));
    c.args(args);
    for v in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "JOB_COMPLETION_INDEX",
        "TORSION_SHARD_COUNT",
    ] {
        c.env_remove(v);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    let o = c.output().unwrap();
    (o.status.success(), String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr))
}

fn run(script: &str, out: &Path, extra: &[&str], env: &[(&str, &str)]) -> String {
    let f = fixture(script);
    let mut args = vec!["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend(extra);
    let (ok, text) = torsion(&args, env);
    assert!(ok, "{args:?}: {text}");
    text
}

fn read(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn sharded_runs_merge_into_the_unsharded_tables() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |n: &str| tmp.path().join(n);
    run("mc.rhai", &d("one"), &["--threads", "1"], &[]);
    run("mc.rhai", &d("all"), &[], &[]);
    for k in 0..4 {
        let spec = format!("{k}/4");
        run("mc.rhai", &d(&format!("s{k}")), &["--shard", &spec, "--threads", "2"], &[]);
    }
    let csv = |dir: &str, name: &str| read(d(dir).join("mc").join(name));
    let one = csv("one", "mc.csv");
    assert_eq!(String::from_utf8_lossy(&one).lines().count(), 24);
    assert_eq!(one, csv("all", "mc.csv"));
    assert!(!d("one/mc/mc.shard.json").exists());
    let shards: Vec<String> = (0..4).map(|k| d(&format!("s{k}")).display().to_string()).collect();
    let mut args = vec!["merge"];
    args.extend(shards.iter().map(String::as_str));
    let merged = d("merged").display().to_string();
    args.extend(["--out", merged.as_str()]);
    let (ok, text) = torsion(&args, &[]);
    assert!(ok, "{text}");
    assert_eq!(read(d("merged/mc/mc.csv")), one);
    assert_eq!(read(d("merged/mc/kp.csv")), csv("one", "kp.csv"));
    // the failed row (Kp < 0) is a row with its error, in every output
    assert!(String::from_utf8_lossy(&csv("one", "kp.csv")).contains("Kp"));

    // the shard from a Slurm array task and from an Indexed Job's index
    run(
        "mc.rhai",
        &d("slurm"),
        &[],
        &[("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_COUNT", "4"), ("SLURM_ARRAY_TASK_MIN", "1")],
    );
    assert_eq!(read(d("slurm/mc/mc.csv")), read(d("s2/mc/mc.csv")));
    run("mc.rhai", &d("k8s"), &["--shard-count", "4"], &[("JOB_COMPLETION_INDEX", "1")]);
    assert_eq!(read(d("k8s/mc/mc.csv")), read(d("s1/mc/mc.csv")));

    // shards of another study (another seed) are refused
    run("mc_seed8.rhai", &d("other"), &["--shard", "3/4"], &[]);
    std::fs::rename(d("other/mc_seed8"), d("other/mc")).unwrap();
    let other = d("other").display().to_string();
    let (ok, text) =
        torsion(&["merge", &shards[0], &shards[1], &shards[2], &other, "--out", &d("bad").display().to_string()], &[]);
    assert!(!ok && text.contains("different studies"), "{text}");
}

#[test]
fn bad_shard_and_thread_options_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let f = fixture("mc.rhai");
    let out = tmp.path().display().to_string();
    let base = ["run", f.to_str().unwrap(), "--out", out.as_str()];
    for (extra, env, want) in [
        (vec!["--shard", "0/0"], vec![], "shard count must be in [1, 100000], got 0"),
        (vec!["--shard", "5/4"], vec![], "shard index must be in [0, 3]"),
        (vec!["--shard", "two"], vec![], "expected K/N"),
        (vec!["--threads", "0"], vec![], "--threads 0: must be in [1, 256]"),
        (vec![], vec![("JOB_COMPLETION_INDEX", "2")], "give --shard-count N or set TORSION_SHARD_COUNT"),
        (vec![], vec![("SLURM_ARRAY_TASK_ID", "1")], "SLURM_ARRAY_TASK_COUNT is not"),
        (vec!["--shard-count", "4"], vec![], "JOB_COMPLETION_INDEX is not set"),
    ] {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(extra.iter());
        let (ok, text) = torsion(&args, &env);
        assert!(!ok && text.contains(want), "{args:?} {env:?}: {text}");
    }
    let (ok, text) = torsion(&["merge", &out, "--out", &tmp.path().join("m").display().to_string()], &[]);
    assert!(!ok && text.contains("no *.shard.json found"), "{text}");
}

/// A shard's sidecar is one of the runner's outputs: listed in the manifest (so the next run
/// may replace or remove it), refused when a file of that name is not the runner's, and a
/// user's file of that name is never removed by an unsharded run.
#[test]
fn shard_sidecars_are_in_the_manifest_and_user_files_of_that_name_are_left_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    run("mc.rhai", &out, &["--shard", "1/2"], &[]);
    let side = out.join("mc/mc.shard.json");
    assert!(side.is_file());
    let manifest = String::from_utf8(read(out.join("mc/.torsion-manifest"))).unwrap();
    assert!(manifest.lines().any(|l| l == "mc.shard.json"), "the sidecar is in the manifest:\n{manifest}");
    // Rerun sharded: the runner's own sidecar is replaced; unsharded: it is removed with the
    // rest of the previous run's files.
    run("mc.rhai", &out, &["--shard", "1/2"], &[]);
    run("mc.rhai", &out, &[], &[]);
    assert!(!side.exists(), "the previous run's sidecar is cleaned by the manifest");
    // A user's file of the sidecar's name: an unsharded run leaves it, a sharded one refuses it.
    std::fs::write(&side, "mine").unwrap();
    run("mc.rhai", &out, &[], &[]);
    assert_eq!(read(side.clone()), b"mine");
    let f = fixture("mc.rhai");
    let (ok, text) = torsion(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap(), "--shard", "0/2"], &[]);
    assert!(!ok, "{text}");
    assert!(text.contains("mc.shard.json") && text.contains("was not written by torsion"), "{text}");
    assert_eq!(read(side), b"mine");
}

#[test]
fn a_study_table_over_the_output_budget_is_refused_before_it_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let f = fixture("mc.rhai");
    let (ok, text) = torsion(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap(), "--max-output", "200"], &[]);
    assert!(!ok, "{text}");
    assert!(
        text.contains("monte_carlo table")
            && text.contains("mc.csv: output limit: the script's files would total")
            && text.contains("more than the limit of 200 bytes (`torsion run --max-output BYTES` changes it)"),
        "{text}"
    );
    assert!(!out.join("mc/mc.csv").exists(), "nothing is written over the budget");
    // with room for it, the same script writes the table
    let (ok, text) = torsion(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()], &[]);
    assert!(ok && out.join("mc/mc.csv").exists(), "{text}");
}
