//! `torsion design` end to end (issue 20, item 3): the system.json it writes, run by
//! `torsion simulate`, gives the step metrics its design.json predicted; bad input is one clear
//! error naming the JSON path or option, and no file is written.
//!
//! Tolerance of the prediction: design.json predicts the exact step of the continuous loop;
//! system.json runs the sampled controller (ZOH, `Ts` = 1 ms) on the exact-ZOH plant. The hold
//! acts like a delay of about `Ts/2`, small against the loops' rise times (0.38 s, 1.6 s), so the
//! rise and peak times agree within 1 % + 2 `Ts` and the overshoot within 0.5 percentage points.

use std::path::Path;
use std::process::Command;
use torsion::harness::metrics::{step_info, StepOptions};

fn torsion(args: &[&str], dir: &Path) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_torsion")).args(args).current_dir(dir).output().unwrap();
    (o.status.success(), format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)))
}

/// The `w_l` column of a recording.
fn load_speed(csv: &Path) -> (Vec<f64>, Vec<f64>) {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head.iter().position(|h| *h == "w_l").unwrap();
    let (mut t, mut y) = (Vec::new(), Vec::new());
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        t.push(v[0]);
        y.push(v[k]);
    }
    (t, y)
}

/// Design, simulate, compare; returns design.json.
fn design_and_simulate(d: &Path, plant: &str, args: &[&str], out: &str) -> serde_json::Value {
    std::fs::write(d.join(format!("{out}.json")), plant).unwrap();
    let p = format!("{out}.json");
    let mut a = vec!["design", "--plant", &p, "--out", out];
    a.extend_from_slice(args);
    let (ok, text) = torsion(&a, d);
    assert!(ok, "{text}");
    let sys = format!("{out}/system.json");
    let (ok, text) = torsion(&["simulate", &sys, "--out", out], d);
    assert!(ok, "{text}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join(out).join("design.json")).unwrap()).unwrap();
    let step = j["step"].as_f64().unwrap();
    let (t, y) = load_speed(&d.join(out).join("system.csv"));
    let o = StepOptions { y0: Some(0.0), y_final: Some(step), ..StepOptions::default() };
    let s = step_info(&t, &y, &o).unwrap();
    let p = &j["predicted"];
    let ts = j["ts"].as_f64().unwrap();
    // The peak time of a response without overshoot, and the settling time of an oscillating one
    // (a 2 % band crossing may jump by a period), are not compared.
    let monotone = p["overshoot"].as_f64().unwrap() < 1.0;
    let second = if monotone { ("settling_time", s.settling_time) } else { ("peak_time", s.peak_time) };
    for (name, got) in [("rise_time", s.rise_time), second] {
        let want = p[name].as_f64().unwrap();
        assert!((got - want).abs() <= 0.01 * want + 2.0 * ts, "{out}: {name} simulated {got} vs predicted {want}");
    }
    let want = p["overshoot"].as_f64().unwrap();
    assert!((s.overshoot - want).abs() <= 0.5, "{out}: overshoot simulated {} vs predicted {want}", s.overshoot);
    j
}

#[test]
fn the_designed_loops_simulate_as_predicted() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    // 000 Sec. IV bench (m = 0, n = 5), identify's format with its extra keys.
    let bench = r#"{"kind": "TwoMass", "params": {"Jm": 0.00218693, "Jl": 0.0057613, "Ks": 0.6126, "b": 0, "bm": 0, "bl": 0},
                   "wr": 19.66, "wa": 10.31, "q": 0.2751, "fit": {"residual": 0.01}}"#;
    let j = design_and_simulate(d, bench, &["--controller", "IP"], "ip");
    assert_eq!(j["controller"], "IP");
    assert!(d.join("ip/step.svg").is_file() && d.join("ip/bode.svg").is_file());
    design_and_simulate(d, bench, &["--controller", "MIP"], "mip");
    // 001 Sec. 4 plant (r = 3, ξ_z = 0.005) at ω_z = 20 rad/s, Jm = 1e-3: PI at the J1 argmax, PID.
    let sec4 = r#"{"params": {"Jm": 0.001, "Jl": 0.008, "Ks": 3.2, "b": 0.0016}}"#;
    let j = design_and_simulate(d, sec4, &["--controller", "PI", "--wp", "1"], "pi");
    assert_eq!(j["active_bound"], "J1");
    assert!(j["J1"].as_f64().unwrap() > 0.0 && j["w_star"].as_f64().unwrap() > 0.0, "{j}");
    design_and_simulate(
        d,
        sec4,
        &["--controller", "PID", "--kd", "0.001", "--tau", "0.005", "--omega-star", "15"],
        "pid",
    );
}

#[test]
fn encoder_limit_and_method_reach_the_system_and_bad_input_writes_nothing() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let bench = r#"{"params": {"Jm": 0.00218693, "Jl": 0.0057613, "Ks": 0.6126}}"#;
    std::fs::write(d.join("bench.json"), bench).unwrap();
    let (ok, out) = torsion(
        &[
            "design",
            "--plant",
            "bench.json",
            "--controller",
            "m-IPD",
            "--encoder",
            "8000",
            "--limit",
            "3.84",
            "--method",
            "1",
            "--out",
            "e",
        ],
        d,
    );
    assert!(ok && out.contains("MIPD design"), "{out}");
    let sys = std::fs::read_to_string(d.join("e/system.json")).unwrap();
    assert!(sys.contains("\"Encoder\"") && sys.contains("3.84") && sys.contains("\"method\""), "{sys}");
    let (ok, out) = torsion(&["simulate", "e/system.json", "--out", "e"], d);
    assert!(ok, "{out}");
    // A second design into the same folder replaces its own files; a file it did not write is kept.
    let (ok, out) = torsion(&["design", "--plant", "bench.json", "--controller", "IP", "--out", "e"], d);
    assert!(ok, "{out}");
    std::fs::create_dir(d.join("mine")).unwrap();
    std::fs::write(d.join("mine/system.json"), "my own").unwrap();
    let (ok, out) = torsion(&["design", "--plant", "bench.json", "--controller", "IP", "--out", "mine"], d);
    assert!(!ok && out.contains("system.json"), "{out}");
    assert_eq!(std::fs::read_to_string(d.join("mine/system.json")).unwrap(), "my own");
    assert!(!d.join("mine/design.json").exists(), "checked before the first write");

    let cases: [(&str, &[&str], &str); 5] = [
        (r#"{"kind": "TwoMass"}"#, &["--controller", "IP"], "params: missing"),
        (
            r#"{"params": {"Jm": -0.002, "Jl": 0.005, "Ks": 0.6}}"#,
            &["--controller", "IP"],
            "params.Jm: -0.002 is out of range",
        ),
        (bench, &["--controller", "PDQ"], "--controller: 'PDQ' is unknown; allowed: IP, MIP, MIPD, PI, PID"),
        (r#"{"params": {"Jm": 1, "Jl": 8, "Ks": 8, "b": 0.08}}"#, &["--controller", "PI"], "needs a way to choose ω*"),
        ("{\"params\": ", &["--controller", "IP"], "not JSON"),
    ];
    for (i, (file, args, want)) in cases.iter().enumerate() {
        std::fs::write(d.join(format!("bad{i}.json")), file).unwrap();
        let (p, o) = (format!("bad{i}.json"), format!("bad{i}"));
        let mut a = vec!["design", "--plant", &p, "--out", &o];
        a.extend_from_slice(args);
        let (ok, out) = torsion(&a, d);
        assert!(!ok && out.contains(want), "case {i}: {out}");
        assert!(i == 2 || i == 3 || out.contains(&p), "case {i}: a file error names the file: {out}");
        assert_eq!(out.matches(want).count(), 1, "printed once: {out}");
        assert!(!out.contains("panicked"), "{out}");
        assert!(!d.join(&o).exists(), "case {i}: no output folder or file is written");
    }
}

#[test]
fn export_fmu_writes_the_tuned_controller() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    std::fs::write(d.join("sec4.json"), r#"{"params": {"Jm": 1, "Jl": 8, "Ks": 8, "b": 0.08}}"#).unwrap();
    let args = [
        "design",
        "--plant",
        "sec4.json",
        "--controller",
        "PID",
        "--kd",
        "2",
        "--tau",
        "0.125",
        "--omega-star",
        "1",
        "--export-fmu",
        "--out",
        "f",
    ];
    let (mut ok, mut out) = torsion(&args, d);
    if !ok && out.contains("libtorsion_fmi") {
        // The FMU binary is built by `cargo test --workspace`; a lone `--test design_cli` may lack it.
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let st = Command::new(cargo)
            .args(["build", "--profile", "test", "-p", "torsion-fmi"])
            .current_dir(root)
            .status()
            .unwrap();
        assert!(st.success());
        (ok, out) = torsion(&args, d);
    }
    assert!(ok, "{out}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("f/design.json")).unwrap()).unwrap();
    let fmu = torsion::fmu::Fmu::open(d.join("f/controller.fmu")).unwrap();
    let spec = fmu.spec();
    let start = |n: &str| spec.vars.iter().find(|v| v.name == n).unwrap().start;
    assert!(spec.kind.ends_with("PID2DoF"), "{}", spec.kind);
    for (var, key) in [("Kp", "kp"), ("Ki", "ki"), ("Kd", "kd"), ("tau", "td")] {
        assert_eq!(start(var), j["gains"][key].as_f64().unwrap(), "{var}");
    }
    assert_eq!(start("Ts"), 1e-3);
}
