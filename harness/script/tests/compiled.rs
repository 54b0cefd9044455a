//! `torsion run --compiled` ([`torsion_script::api::system::set_compiled`]) and the study option
//! `compiled: true` against the interpreted master: one script, run once interpreted and once
//! compiled into two output folders, writes the same bytes in every CSV. The script holds the bench
//! systems of the scripts that the generated code supports — the IP bench of fig13/fig14 (encoder,
//! backward-Euler controller, torque limit), the m-IP and the m-IPD bench at q = 0.7964 with a load
//! step (fig14), the PI2DoF/PID2DoF loops of p001 (Fig. 6, decimated recording, disturbance step) —
//! and a Monte Carlo study and a sweep over the IP bench (metrics of every kind: step, window,
//! limit). Within the interpreted pass, a study with `compiled: true` writes the table of the same
//! study without it. Under `--compiled`, a system holding a block kind the generated code does not
//! have is refused by name.
//!
//! Cost: one cdylib build per structure (4 here) into `$CARGO_TARGET_DIR/codegen-tests-cache` when
//! the cache is cold (≈ 8 s each on this 2-core machine), a few seconds when warm.

use std::path::{Path, PathBuf};
use torsion_script::{run_script, Limits, Status};

const SRC: &str = r#"
let b = bench(0, 5);
let g = design_ip(b.q).physical(b);
bench_system(b, "IP", g, #{ step: 20.0, t_step: 0.1, method: 1 }).run(0.8, "ip");
let b2 = bench(2, 0);
bench_system(b2, "MIP", design_mip(b2.q).physical(b2), #{ step: 20.0, t_step: 0.1, method: 1 }).run(0.8, "mip");
bench_system(b2, "MIPD", design_mipd(b2.q).physical(b2),
             #{ step: 20.0, t_step: 0.1, method: 1, load_torque: -0.5, t_load: 0.4 }).run(0.8, "mipd");

fn loop_run(kind, name) {
    let sys = system(1e-3);
    sys.add("ref", "Step", #{ t_step: 0.1, amplitude: 1.0 });
    sys.add("dist", "Step", #{ t_step: 1.0, amplitude: -1.0 });
    sys.add("plant", "TwoMass", #{ Jm: 1.0, Jl: 8.0, Ks: 8.0, b: 0.08 });
    let p = #{ Ts: 1e-3, method: 0, Kp: 6.4, Ki: 4.0, wp: 1.0 };
    if kind == "PID2DoF" { p.Kd = 2.0; p.tau = 0.05; p.wd = 1.0; }
    sys.add("ctrl", kind, p);
    sys.connect("ref.y", "ctrl.r");
    sys.connect("plant.w_m", "ctrl.y");
    sys.connect("ctrl.u", "plant.tau_m");
    sys.connect("dist.y", "plant.tau_l");
    sys.record("ref.y", "w_ref");
    sys.record("plant.w_m", "w_m");
    sys.record("plant.w_l", "w_l");
    sys.record("ctrl.u", "tau");
    sys.every(10);
    sys.run(2.0, name)
}
loop_run("PI2DoF", "pi");
loop_run("PID2DoF", "pid");

let sys = bench_system(b, "IP", g, #{ step: 20.0, t_step: 0.1, method: 1 });
let o = #{ metrics: #{ w_l: ["overshoot", "settling_time", "final"], tau: ["frac_at_limit", "max_abs"],
                       w_m: ["rms", "peak_to_peak", "mean"] },
           limit: b.torque_limit, window: [0.3, 0.8], step: #{ t_step: 0.1, final: 20.0 }, seed: 7 };
let dists = #{ "plant.Jl": #{ uniform: [0.8 * b.jl, 1.2 * b.jl] }, "plant.Ks": #{ normal: [b.ks, 0.05 * b.ks] } };
o.name = "mc";
let t = monte_carlo(sys, 0.8, 6, dists, o);
assert_true("six rows, none failed", t.len() == 6 && t.failed == 0);
o.name = "mc_opt";
o.compiled = true;
monte_carlo(sys, 0.8, 6, dists, o);
o.name = "mc_int";
o.compiled = false;
monte_carlo(sys, 0.8, 6, dists, o);
let s = #{ metrics: o.metrics, limit: o.limit, step: o.step, name: "sweep" };
sweep(sys, 0.8, #{ "ctrl.Kp": [0.5 * g.kp, g.kp, 1.5 * g.kp] }, s);
"#;

const NOISE: &str = r#"
let sys = system(1e-3);
sys.add("n", "Noise", #{ sd: 1.0 });
sys.record("n.y", "y");
sys.run(0.1, "noise");
assert_true("not reached under --compiled", true);
"#;

fn run(dir: &Path, name: &str, src: &str) -> (Status, String, PathBuf) {
    let p = dir.join(format!("{name}.rhai"));
    std::fs::write(&p, src).unwrap();
    let out = dir.join(name);
    let r = run_script(&p, &out, &Limits::default(), false);
    let why = format!("{:?} {:?}", r.error, r.assertions.iter().filter(|a| !a.passed).collect::<Vec<_>>());
    (r.status, why, out)
}

fn csvs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
        .collect();
    v.sort();
    v
}

#[test]
fn the_scripts_bench_systems_and_studies_run_compiled_write_the_interpreted_bytes() {
    let base = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    std::env::set_var("TORSION_CACHE_DIR", base.join("codegen-tests-cache"));
    let tmp = tempfile::tempdir().unwrap();

    torsion_script::api::system::set_compiled(false);
    let (status, why, out) = run(tmp.path(), "interpreted", SRC);
    assert_eq!(status, Status::Pass, "{why}");
    let want = csvs(&out);
    let names: Vec<&str> = want.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        ["ip.csv", "mc.csv", "mc_int.csv", "mc_opt.csv", "mip.csv", "mipd.csv", "pi.csv", "pid.csv", "sweep.csv"]
    );
    let table = |n: &str| &want.iter().find(|(m, _)| m == n).unwrap().1;
    assert!(table("mc_opt.csv") == table("mc_int.csv"), "compiled: true writes the interpreted table");
    assert!(table("mc.csv") == table("mc_int.csv"));

    torsion_script::api::system::set_compiled(true);
    let (status, why, out) = run(tmp.path(), "compiled", SRC);
    let (noise, noise_why, _) = run(tmp.path(), "noise", NOISE);
    torsion_script::api::system::set_compiled(false);
    assert_eq!(status, Status::Pass, "{why}");
    let got = csvs(&out);
    assert_eq!(got.len(), want.len());
    for ((n, a), (_, b)) in want.iter().zip(&got) {
        assert!(a == b, "{n}: the compiled run writes other bytes");
    }
    assert_ne!(noise, Status::Pass);
    assert!(
        noise_why
            .contains("run 'noise' (compiled): instance 'n' is of kind Noise, which torsion codegen does not support"),
        "{noise_why}"
    );
}
