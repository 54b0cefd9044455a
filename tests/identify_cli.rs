//! `torsion identify` end to end (issue 20, item 2): a closed-loop record of torsion's bench
//! written as CSV, identified by the binary; plant.json has the issue's layout and the target
//! accuracy; rhai's `identify(t, u, y, opts)` returns the same content; bad input is one error
//! and writes no plant.json.

#[path = "../components/identify/tests/support/mod.rs"]
mod support;

use std::fmt::Write;
use std::path::Path;
use std::process::Command;
use torsion_identify::Params;

fn torsion(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_torsion")).args(args).current_dir(dir).output().unwrap()
}

fn write_csv(path: &Path, t: &[f64], cols: &[(&str, &[f64])]) {
    let mut s = String::from("time");
    for (n, _) in cols {
        write!(s, ",{n}").unwrap();
    }
    s.push('\n');
    for k in 0..t.len() {
        write!(s, "{}", t[k]).unwrap();
        for (_, c) in cols {
            write!(s, ",{}", c[k]).unwrap();
        }
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn identify_writes_plant_json_and_frf_svg_and_rhai_returns_the_same_content() {
    let dir = tempfile::tempdir().unwrap();
    let truth = Params { jm: 0.004, jl: 0.006, ks: 150.0, b: 0.02, bm: 0.001, bl: 0.002 };
    let (kp, ki) = support::slow_pi(&truth);
    let rec = support::bench_record(&truth, support::Loop::Closed { kp, ki, wp: 1.0 }, 1.0, 99, 20.0);
    let t: Vec<f64> = (0..rec.len()).map(|k| rec.t0 + k as f64 * support::TS).collect();
    let e = rec.e.clone().unwrap();
    write_csv(&dir.path().join("rec.csv"), &t, &[("tau", &rec.u), ("w", &rec.y), ("e", &e)]);
    let o = torsion(
        &["identify", "rec.csv", "--input", "tau", "--output", "w", "--excitation", "e", "--out", "id"],
        dir.path(),
    );
    let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{stderr}");
    for row in ["Jm ", "Jl ", "Ks ", "wr ", "wa ", "xi_z ", "S_ey/S_eu", "plant.json", "frf.svg"] {
        assert!(stdout.contains(row), "table has no '{row}':\n{stdout}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("id/plant.json")).unwrap()).unwrap();
    assert_eq!(json["kind"], "TwoMass");
    for k in ["Jm", "Jl", "Ks", "b", "bm", "bl"] {
        assert!(json["params"][k].as_f64().is_some_and(|x| x > 0.0), "params.{k}");
    }
    for k in ["wr", "wa", "q", "r", "xi_z"] {
        assert!(json[k].as_f64().is_some(), "{k}");
    }
    for k in ["band", "residual", "coherence", "points", "iterations", "estimator", "nfft", "segments", "ts"] {
        assert!(!json["fit"][k].is_null(), "fit.{k}");
    }
    assert_eq!(json["fit"]["estimator"], "S_ey/S_eu");
    let jm = json["params"]["Jm"].as_f64().unwrap();
    assert!((jm / truth.jm - 1.0).abs() < 0.03, "Jm = {jm}");
    let tm = truth.two_mass().unwrap();
    assert!((json["wr"].as_f64().unwrap() / tm.wr() - 1.0).abs() < 0.01);
    let (w, d) = (json["uncertainty"]["w"].as_array().unwrap(), json["uncertainty"]["delta"].as_array().unwrap());
    assert!(w.len() > 20 && w.len() == d.len());
    let svg = std::fs::read_to_string(dir.path().join("id/frf.svg")).unwrap();
    for text in [
        "magnitude [dB",
        "phase [deg]",
        "coherence",
        "measured",
        "fit (sampled model)",
        "frequency [rad/s]",
        "fitted band",
    ] {
        assert!(svg.contains(text), "frf.svg has no '{text}'");
    }
    assert!(svg.contains("rec.csv: closed-loop S_ey/S_eu response"), "the title names the record by its file name");

    // a second run replaces its own files; a user's frf.svg in another folder is kept and nothing is written
    let again = ["identify", "rec.csv", "--input", "tau", "--output", "w", "--excitation", "e", "--out", "id"];
    assert!(torsion(&again, dir.path()).status.success(), "a second identify into the same folder");
    std::fs::create_dir(dir.path().join("mine")).unwrap();
    std::fs::write(dir.path().join("mine/frf.svg"), "my figure").unwrap();
    let o = torsion(&["identify", "rec.csv", "--input", "tau", "--output", "w", "--out", "mine"], dir.path());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && stderr.contains("was not written by torsion"), "{stderr}");
    assert_eq!(std::fs::read_to_string(dir.path().join("mine/frf.svg")).unwrap(), "my figure");
    assert!(!dir.path().join("mine/plant.json").exists(), "nothing is written");

    // rhai on the same record: the same numbers (the CSV round-trips every f64 exactly)
    let engine = torsion_script::api::engine(&torsion_script::api::EngineLimits::default());
    let mut scope = rhai::Scope::new();
    scope.push("t", torsion_script::api::to_array(&t));
    scope.push("u", torsion_script::api::to_array(&rec.u));
    scope.push("y", torsion_script::api::to_array(&rec.y));
    scope.push("e", torsion_script::api::to_array(&e));
    let m: rhai::Map = engine.eval_with_scope(&mut scope, "identify(t, u, y, #{ excitation: e })").unwrap();
    let params = m["params"].clone().cast::<rhai::Map>();
    for k in ["Jm", "Jl", "Ks", "b", "bm", "bl"] {
        assert_eq!(params[k].as_float().unwrap(), json["params"][k].as_f64().unwrap(), "params.{k}");
    }
    for k in ["wr", "wa", "q", "r", "xi_z"] {
        assert_eq!(m[k].as_float().unwrap(), json[k].as_f64().unwrap(), "{k}");
    }
    let unc = m["uncertainty"].clone().cast::<rhai::Map>();
    assert_eq!(unc["delta"].clone().cast::<rhai::Array>().len(), d.len());
    assert_eq!(m["fit"].clone().cast::<rhai::Map>()["estimator"].clone().into_string().unwrap(), "S_ey/S_eu");
}

#[test]
fn bad_records_are_one_error_and_write_no_plant_json() {
    let dir = tempfile::tempdir().unwrap();
    let truth = Params { jm: 0.01, jl: 0.03, ks: 300.0, b: 0.05, bm: 0.002, bl: 0.001 };
    let rec = support::bench_record(&truth, support::Loop::Open, 4.0, 5, 10.0);
    let t: Vec<f64> = (0..rec.len()).map(|k| k as f64 * support::TS).collect();
    type Change = Box<dyn Fn(&mut Vec<f64>, &mut Vec<f64>)>;
    let cases: Vec<(&str, Change, &[&str], &str)> = vec![
        ("nan", Box::new(|_, y| y[100] = f64::NAN), &[], "column 'w', row 101: value 'NaN' is not a finite number"),
        ("backwards", Box::new(|t, _| t[50] = t[48]), &[], "time is not increasing at row 51"),
        ("jitter", Box::new(|t, _| t[70] += 3e-4), &[], "sampling is not uniform at row 71"),
        // 10 s give 1024-sample segments, Δω = 6.1 rad/s: a band from 5 rad/s is not resolved
        ("short", Box::new(|_, _| ()), &["--band", "5,600"], "record too short: the band starts at 5 rad/s"),
        ("flat", Box::new(|_, y| y.iter_mut().for_each(|v| *v = 1.0)), &[], "no excitation in the band"),
    ];
    for (name, change, extra, want) in cases {
        let (mut tt, mut y) = (t.clone(), rec.y.clone());
        change(&mut tt, &mut y);
        let u = &rec.u[..tt.len()];
        write_csv(&dir.path().join(format!("{name}.csv")), &tt, &[("tau", u), ("w", &y)]);
        let out = format!("out_{name}");
        let file = format!("{name}.csv");
        let mut args = vec!["identify", &file, "--input", "tau", "--output", "w", "--out", &out];
        args.extend_from_slice(extra);
        let o = torsion(&args, dir.path());
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name}: succeeded");
        assert!(stderr.contains(want), "{name}: {stderr}");
        assert_eq!(stderr.matches("error:").count(), 1, "{name}: {stderr}");
        assert!(!dir.path().join(&out).join("plant.json").exists(), "{name}: plant.json written");
    }
}
