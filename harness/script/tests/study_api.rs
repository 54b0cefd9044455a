//! `sweep`, `monte_carlo` and `Table` through the runner: the table against recorded runs of the
//! same rows (`step_info` of the runner), the CSV in the output folder, bad input.

use torsion_script::{run_script, Limits, ScriptReport, Status};

fn run_src(src: &str) -> (ScriptReport, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("inline.rhai");
    std::fs::write(&p, src).unwrap();
    let r = run_script(&p, &dir.path().join("out"), &Limits::default(), false);
    (r, dir)
}

const BENCH: &str = r#"
let b = bench(0, 5);
let g = design_ip(b.q).physical(b);
let sys = bench_system(b, "IP", g);
"#;

#[test]
fn a_monte_carlo_table_agrees_with_step_info_of_recorded_runs_of_the_same_rows() {
    let src = BENCH.to_string()
        + r#"
let t = monte_carlo(sys, 1.0, 8, #{ "plant.Jl": #{ uniform: [0.8 * b.jl, 1.2 * b.jl] },
                                     "plant.Ks": #{ normal: [b.ks, 0.05 * b.ks] } },
                    #{ metrics: #{ w_l: ["overshoot", "settling_time", "peak_to_peak"], tau: ["max_abs"] },
                       step: #{ final: 10.0 }, window: [0.5, 1.0], seed: 3 });
assert_true("eight rows", t.len() == 8);
let jl = t.column("plant.Jl");
let ks = t.column("plant.Ks");
for i in 0..t.len() {
    let row = t.row(i);
    sys.set("plant.Jl", jl[i]);
    sys.set("plant.Ks", ks[i]);
    let r = sys.run(1.0, "row" + i);
    let info = step_info(r["w_l"], #{ final: 10.0 });
    assert_true("overshoot of row " + i, row["w_l.overshoot"] == info.overshoot);
    assert_true("settling time of row " + i, row["w_l.settling_time"] == info.settling_time);
    assert_true("p2p of row " + i, row["w_l.peak_to_peak"] == peak_to_peak(r["w_l"].window(0.5, 1.0)));
    assert_true("max |tau| of row " + i, row["tau.max_abs"] == r["tau"].window(0.5, 1.0).abs().max());
}
assert_true("the rows differ", t.max("w_l.overshoot") > t.min("w_l.overshoot"));
let med = t.median("w_l.settling_time");
let fast = t.filter(|row| row["w_l.settling_time"] < med);
assert_true("filter keeps a part", fast.len() >= 1 && fast.len() < 8);
assert_true("quantiles are ordered", t.quantile("w_l.overshoot", 0.1) <= t.quantile("w_l.overshoot", 0.9));
assert_true("csv path", t.csv.ends_with("monte_carlo.csv"));
let s = sweep(sys, 0.2, #{ "ctrl.Kp": [g.kp, 1.1 * g.kp], "ctrl.Ki": [g.ki, 0.9 * g.ki, 0.8 * g.ki] },
              #{ metrics: #{ w_l: ["final"] }, name: "kp_ki" });
assert_true("full factorial", s.len() == 6);
let z = sweep(sys, 0.2, #{ "ctrl.Kp": [g.kp, 1.1 * g.kp], "ctrl.Ki": [g.ki, 0.9 * g.ki] },
              #{ metrics: #{ w_l: ["final"] }, zip: true });
assert_true("zipped", z.len() == 2);
"#;
    let (r, dir) = run_src(&src);
    let failed: Vec<_> = r.assertions.iter().filter(|a| !a.passed).map(|a| a.text.clone()).collect();
    assert_eq!(r.status, Status::Pass, "{:?} {failed:?}", r.error);
    let csv = std::fs::read_to_string(dir.path().join("out/monte_carlo.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "run,plant.Jl,plant.Ks,tau.max_abs,w_l.overshoot,w_l.settling_time,w_l.peak_to_peak,error,ended"
    );
    assert_eq!(csv.lines().count(), 9);
    assert!(dir.path().join("out/kp_ki.csv").is_file() && dir.path().join("out/sweep.csv").is_file());
    assert!(r.outputs.iter().any(|o| o.ends_with("kp_ki.csv")));
}

fn error_of(call: &str) -> String {
    let (r, _d) = run_src(&(BENCH.to_string() + call));
    assert_eq!(r.status, Status::Error, "{call}: {r:?}");
    r.error.unwrap().message
}

#[test]
fn bad_studies_are_script_errors_naming_the_option() {
    let m = r#"#{ metrics: #{ w_l: ["overshoot"] } }"#;
    for (call, want) in [
        (format!(r#"sweep(sys, 0.2, #{{ "plant.nope": [1.0] }}, {m});"#), "no variable named 'nope'"),
        (format!(r#"sweep(sys, 0.2, #{{ "ghost.Jl": [1.0] }}, {m});"#), "no instance named 'ghost'"),
        (format!(r#"sweep(sys, 0.2, #{{ "plant.Jl": ["a"] }}, {m});"#), "grid 'plant.Jl'[0] must be a number"),
        (format!(r#"sweep(sys, 0.2, #{{ "plant.Jl": 3.0 }}, {m});"#), "must be an array of numbers"),
        (format!(r#"sweep(sys, 0.2, #{{ "plant.Jl": [] }}, {m});"#), "grid 'plant.Jl': the array of values is empty"),
        (format!(r#"sweep(sys, 0.2, #{{}}, {m});"#), "the grid is empty"),
        (format!(r#"monte_carlo(sys, 0.2, 10, #{{ "plant.Jl": #{{ normal: [1.0, -1.0] }} }}, {m});"#), "sd >= 0"),
        (format!(r#"monte_carlo(sys, 0.2, 10, #{{ "plant.Jl": #{{ uniform: [2.0, 1.0] }} }}, {m});"#), "lo <= hi"),
        (format!(r#"monte_carlo(sys, 0.2, 0, #{{ "plant.Jl": #{{ uniform: [1.0, 2.0] }} }}, {m});"#), "n = 0 runs"),
        (
            format!(r#"monte_carlo(sys, 0.2, 100000000, #{{ "plant.Jl": #{{ uniform: [1.0, 2.0] }} }}, {m});"#),
            "[1, 1000000]",
        ),
        (r#"sweep(sys, 0.2, #{ "plant.Jl": [1.0] });"#.to_string(), "option 'metrics' is required"),
        (
            r#"sweep(sys, 0.2, #{ "plant.Jl": [1.0] }, #{ metrics: #{ w_l: ["wobble"] } });"#.to_string(),
            "unknown metric",
        ),
        (
            r#"sweep(sys, 0.2, #{ "plant.Jl": [1.0] }, #{ metrics: #{ w_l: ["overshoot"] }, nope: 1 });"#.to_string(),
            "unknown option 'nope'",
        ),
        (format!(r#"let t = sweep(sys, 0.2, #{{ "plant.Jl": [b.jl] }}, {m}); t.column("x");"#), "no column 'x'"),
    ] {
        let e = error_of(&call);
        assert!(e.contains(want), "{call}: {e}");
    }
}
