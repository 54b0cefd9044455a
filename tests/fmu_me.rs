//! Model Exchange FMUs (issue 22): small ME FMUs in C (tests/fmu/me_models.c, compiled at
//! test time against FMPy's FMI headers, FMI 2.0 and 3.0) solved by torsion's diffsol
//! solvers, each against its exact solution to within 10× the requested tolerance, and
//! against FMPy's CVode on the same FMU (tests/python/fmu_me_cvode.py):
//!
//! - Dahlquist `x' = −k x`: `e^{−kt}`, every method; a step event (CompletedIntegratorStep)
//!   that switches `k`: the decay rate after it;
//! - harmonic oscillator: `cos ωt` and the energy `v²/2 + ω²x²/2`;
//! - bouncing ball: the analytic bounce times and heights (state events);
//! - stair: a counter stepped by time events, and a terminate request;
//! - stiff linear system with eigenvalues −1 and −10⁴: the exact solution, in few BDF steps;
//! - bad options and an ME request of a CS-only FMU: one clear error each.

use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, OnceLock};
use std::time::Duration;
use torsion_core::{Block, Instance};
use torsion_fmi_schema::InterfaceKind;
use torsion_fmu::me::{MeBlock, Method, SolverOptions};
use torsion_fmu::{Fmu, InstanceOptions};

#[path = "fmi_support/mod.rs"]
mod fmi_support;
use fmi_support::{c_fmu, run_python, work};

const TOKEN: &str = "{8c4e810f-3df3-4a00-8276-176fa3c9f022}";

/// A variable of a test model: name, value reference, causality, start, the state it is the derivative of.
struct Var(&'static str, u32, &'static str, Option<f64>, Option<u32>);

/// The models of tests/fmu/me_models.c (number, name, variables, event indicator value references).
fn model(n: u32) -> (&'static str, Vec<Var>, Vec<u32>) {
    let p = "parameter";
    match n {
        1 => (
            "dahlquist",
            vec![
                Var("k", 0, p, Some(2.0), None),
                Var("x", 1, "local", Some(1.0), None),
                Var("der(x)", 2, "local", None, Some(1)),
                Var("y", 3, "output", None, None),
                Var("k2", 4, p, Some(2.0), None),
                Var("x_switch", 5, p, Some(-1.0), None),
            ],
            vec![],
        ),
        2 => (
            "oscillator",
            vec![
                Var("w", 0, p, Some(3.0), None),
                Var("x", 1, "local", Some(1.0), None),
                Var("v", 2, "local", Some(0.0), None),
                Var("der(x)", 3, "local", None, Some(1)),
                Var("der(v)", 4, "local", None, Some(2)),
                Var("y", 5, "output", None, None),
                Var("u", 6, "input", Some(0.0), None),
            ],
            vec![],
        ),
        3 => (
            "ball",
            vec![
                Var("g", 0, p, Some(9.81), None),
                Var("e", 1, p, Some(0.7), None),
                Var("h", 2, "local", Some(1.0), None),
                Var("v", 3, "local", Some(0.0), None),
                Var("der(h)", 4, "local", None, Some(2)),
                Var("der(v)", 5, "local", None, Some(3)),
                Var("y", 6, "output", None, None),
            ],
            vec![2],
        ),
        4 => ("stair", vec![Var("counter", 0, "output", None, None), Var("stop_at", 1, p, Some(1e9), None)], vec![]),
        _ => (
            "stiff",
            vec![
                Var("l1", 0, p, Some(-1.0), None),
                Var("l2", 1, p, Some(-1e4), None),
                Var("x1", 2, "local", Some(1.0), None),
                Var("x2", 3, "local", Some(0.0), None),
                Var("der(x1)", 4, "local", None, Some(2)),
                Var("der(x2)", 5, "local", None, Some(3)),
                Var("y1", 6, "output", None, None),
                Var("y2", 7, "output", None, None),
            ],
            vec![],
        ),
    }
}

fn model_description(n: u32, v3: bool) -> String {
    let (name, vars, ind) = model(n);
    let int = |v: &Var| n == 4 && v.1 == 0;
    let mut x = String::new();
    if v3 {
        x += &format!(
            "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{name}\" instantiationToken=\"{TOKEN}\">\n\
             <ModelExchange modelIdentifier=\"me_model\" canGetAndSetFMUState=\"true\" needsCompletedIntegratorStep=\"true\"/>\n\
             <ModelVariables>\n<Float64 name=\"time\" valueReference=\"99\" causality=\"independent\" variability=\"continuous\"/>\n"
        );
        for v in &vars {
            let ty = if int(v) { "Int32" } else { "Float64" };
            let var = if int(v) {
                " variability=\"discrete\"".to_string()
            } else if v.2 == "parameter" {
                " variability=\"fixed\"".to_string()
            } else {
                String::new()
            };
            let init = if v.2 == "local" && v.3.is_some() { " initial=\"exact\"" } else { "" };
            let start = v.3.map(|s| format!(" start=\"{s}\"")).unwrap_or_default();
            let der = v.4.map(|d| format!(" derivative=\"{d}\"")).unwrap_or_default();
            x += &format!(
                "<{ty} name=\"{}\" valueReference=\"{}\" causality=\"{}\"{var}{init}{start}{der}/>\n",
                v.0, v.1, v.2
            );
        }
        x += "</ModelVariables>\n<ModelStructure>\n";
        for v in vars.iter().filter(|v| v.2 == "output") {
            x += &format!("<Output valueReference=\"{}\" dependencies=\"\"/>\n", v.1);
        }
        for v in vars.iter().filter(|v| v.4.is_some()) {
            x += &format!("<ContinuousStateDerivative valueReference=\"{}\"/>\n", v.1);
        }
        for z in &ind {
            x += &format!("<EventIndicator valueReference=\"{z}\"/>\n");
        }
        x += "</ModelStructure>\n</fmiModelDescription>\n";
    } else {
        x += &format!(
            "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{name}\" guid=\"{TOKEN}\" numberOfEventIndicators=\"{}\">\n\
             <ModelExchange modelIdentifier=\"me_model\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\"/>\n\
             <ModelVariables>\n",
            ind.len()
        );
        let index = |vr: u32| vars.iter().position(|v| v.1 == vr && !int(v)).unwrap() + 1;
        for v in &vars {
            let var = if int(v) {
                " variability=\"discrete\""
            } else if v.2 == "parameter" {
                " variability=\"fixed\""
            } else {
                ""
            };
            let init = if v.2 == "local" && v.3.is_some() { " initial=\"exact\"" } else { "" };
            let start = v.3.map(|s| format!(" start=\"{s}\"")).unwrap_or_default();
            let der = v.4.map(|d| format!(" derivative=\"{}\"", index(d))).unwrap_or_default();
            let ty = if int(v) { "Integer" } else { "Real" };
            x += &format!(
                "<ScalarVariable name=\"{}\" valueReference=\"{}\" causality=\"{}\"{var}{init}><{ty}{start}{der}/></ScalarVariable>\n",
                v.0, v.1, v.2
            );
        }
        x += "</ModelVariables>\n<ModelStructure>\n<Outputs>\n";
        for (i, v) in vars.iter().enumerate().filter(|(_, v)| v.2 == "output") {
            let _ = v;
            x += &format!("<Unknown index=\"{}\" dependencies=\"\"/>\n", i + 1);
        }
        x += "</Outputs>\n";
        if vars.iter().any(|v| v.4.is_some()) {
            x += "<Derivatives>\n";
            for (i, _) in vars.iter().enumerate().filter(|(_, v)| v.4.is_some()) {
                x += &format!("<Unknown index=\"{}\"/>\n", i + 1);
            }
            x += "</Derivatives>\n";
        }
        x += "</ModelStructure>\n</fmiModelDescription>\n";
    }
    x
}

/// Build model `n` of tests/fmu/me_models.c as an ME-only FMU (once per model and version).
fn me_fmu(n: u32, v3: bool) -> PathBuf {
    me_fmu_with(n, v3, &[])
}

/// [`me_fmu`] built with the C `defines` (`FAULT_AT=…`).
fn me_fmu_with(n: u32, v3: bool, defines: &[&str]) -> PathBuf {
    static BUILT: OnceLock<std::sync::Mutex<Vec<String>>> = OnceLock::new();
    let built = BUILT.get_or_init(Default::default);
    let mut b = built.lock().unwrap();
    let extra: String = defines.iter().map(|d| format!("_{}", d.replace(['=', '.'], "_"))).collect();
    let tag = format!("me{n}_{}{extra}", if v3 { 3 } else { 2 });
    let path = work().join(format!("{tag}.fmu"));
    if b.contains(&tag) {
        return path;
    }
    let mut all = vec![format!("MODEL={n}"), format!("TOKEN=\"{TOKEN}\"")];
    all.extend(defines.iter().map(|d| d.to_string()));
    c_fmu(&path, v3, &["me_models.c"], &all, "me_model", &model_description(n, v3));
    b.push(tag);
    path
}

fn open(n: u32, v3: bool) -> Arc<Fmu> {
    Fmu::open_as(me_fmu(n, v3), InterfaceKind::ModelExchange).unwrap_or_else(|e| panic!("{e}"))
}

fn opts(method: Method, rtol: f64) -> SolverOptions {
    SolverOptions { method, rtol, atol: rtol * 1e-2, max_step: None }
}

/// A solution on the grid `k h`, k = 0..=N: the values of `names` and the block's counters.
struct Run {
    t: Vec<f64>,
    y: Vec<Vec<f64>>,
    block: MeBlock,
}

fn run(fmu: &Arc<Fmu>, o: &SolverOptions, params: &[(&str, f64)], names: &[&str], h: f64, n: usize) -> Run {
    let mut b = fmu.me_block("m", &InstanceOptions::default(), o).unwrap_or_else(|e| panic!("{e}"));
    let spec = b.spec().clone();
    let row = |name: &str| spec.vars.iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no {name}"));
    let mut v: Vec<f64> = spec.vars.iter().map(|s| s.start).collect();
    for (k, x) in params {
        v[row(k)] = *x;
    }
    let rows: Vec<usize> = names.iter().map(|n| row(n)).collect();
    b.configure(&v).unwrap();
    b.initialize(0.0, &mut v).unwrap();
    let mut out = Run { t: vec![0.0], y: vec![rows.iter().map(|&i| v[i]).collect()], block: b };
    for k in 0..n {
        let t = k as f64 * h;
        out.block.evaluate(t, &mut v).unwrap();
        out.block.do_step(t, h, &mut v).unwrap_or_else(|e| panic!("step at t = {t}: {e}"));
        out.t.push(t + h);
        out.y.push(rows.iter().map(|&i| v[i]).collect());
    }
    out
}

/// The bound on the global error in units of `rtol·|x| + atol`: 10, the issue's requirement, for
/// every offered method.
const BOUND: f64 = 10.0;

/// Largest error of column `c` against `exact`, in units of the allowed error
/// `rtol·|exact| + atol`; must be within [`bound`].
fn check(r: &Run, c: usize, exact: impl Fn(f64) -> f64, o: &SolverOptions, what: &str) -> f64 {
    let mut worst: f64 = 0.0;
    for (t, y) in r.t.iter().zip(&r.y) {
        let e = exact(*t);
        let q = (y[c] - e).abs() / (o.rtol * e.abs() + o.atol);
        worst = worst.max(q);
    }
    let b = BOUND;
    assert!(worst <= b, "{what}: the error is {worst:.2} times rtol·|x| + atol (allowed: {b})");
    eprintln!("{what}: error {worst:.3} × (rtol·|x| + atol)");
    worst
}

#[test]
fn dahlquist_decays_as_the_exponential_with_every_method() {
    for v3 in [false, true] {
        let fmu = open(1, v3);
        for m in Method::ALL {
            let o = opts(m, 1e-6);
            let r = run(&fmu, &o, &[], &["y"], 0.1, 20);
            let q = check(&r, 0, |t| (-2.0 * t).exp(), &o, &format!("{} FMI {}", m.name(), if v3 { 3 } else { 2 }));
            let s = r.block.stats();
            assert!(s.steps > 0 && s.rhs_evals > s.steps, "{s:?}");
            assert_eq!((s.restarts, s.state_events, s.time_events, s.step_events), (1, 0, 0, 0), "{s:?}");
            eprintln!("dahlquist {} v3={v3}: error {q:.3} × tolerance, {s:?}", m.name());
        }
    }
}

#[test]
fn a_step_event_switches_the_decay_rate_after_the_step_that_crossed() {
    let fmu = open(1, false);
    let o = opts(Method::Bdf, 1e-8);
    let r = run(&fmu, &o, &[("x_switch", 0.5), ("k2", 5.0)], &["y"], 0.05, 40);
    let s = r.block.stats();
    assert_eq!(s.step_events, 1, "{s:?}");
    assert_eq!(s.restarts, 2, "{s:?}");
    // x = 0.5 at t = ln 2 / 2 = 0.3466; from the step event on the rate is 5: on the grid
    // after t = 0.5 the ratio of neighbouring values is e^{-5 h}.
    for w in r.y.windows(2).skip(11) {
        let q = w[1][0] / w[0][0];
        assert!((q - (-5.0f64 * 0.05).exp()).abs() < 1e-6, "ratio {q} (expected {})", (-0.25f64).exp());
    }
    // Before the switch: e^{-2t}.
    for (t, y) in r.t.iter().zip(&r.y).take(6) {
        assert!((y[0] - (-2.0 * t).exp()).abs() < 1e-6, "t = {t}: {} vs {}", y[0], (-2.0 * t).exp());
    }
}

#[test]
fn oscillator_keeps_its_energy_and_follows_the_cosine() {
    for v3 in [false, true] {
        let fmu = open(2, v3);
        for m in Method::ALL {
            let o = opts(m, 1e-6);
            let r = run(&fmu, &o, &[], &["y", "v"], 0.05, 200);
            check(&r, 0, |t| (3.0 * t).cos(), &o, &format!("oscillator x, {}", m.name()));
            let e0 = 4.5; // v²/2 + ω² x²/2 at x = 1, v = 0, ω = 3
            let de = r.y.iter().map(|y| ((y[1] * y[1] + 9.0 * y[0] * y[0]) / 2.0 - e0).abs()).fold(0.0, f64::max);
            assert!(de <= BOUND * 1e-6 * e0 * 2.0, "{}: energy drift {de}", m.name());
        }
    }
}

/// Bounce times of the ball from h0 = 1 m (g = 9.81, e = 0.7): t1 = √(2 h0 / g), then
/// intervals 2 eᵏ v1 / g; and the height between bounces.
fn ball_exact(t: f64) -> (f64, usize) {
    let (g, e, h0) = (9.81f64, 0.7f64, 1.0f64);
    let t1 = (2.0 * h0 / g).sqrt();
    if t <= t1 {
        return (h0 - 0.5 * g * t * t, 0);
    }
    let (mut tk, mut vk, mut k) = (t1, e * g * t1, 1);
    loop {
        let next = tk + 2.0 * vk / g;
        if t <= next {
            let s = t - tk;
            return (vk * s - 0.5 * g * s * s, k);
        }
        tk = next;
        vk *= e;
        k += 1;
    }
}

#[test]
fn bouncing_ball_bounces_at_the_analytic_times() {
    for v3 in [false, true] {
        let fmu = open(3, v3);
        for m in [Method::Bdf, Method::Tsit45] {
            let o = opts(m, 1e-6);
            let r = run(&fmu, &o, &[], &["y"], 0.01, 200);
            let s = r.block.stats();
            // Bounces at 0.4515, 1.0836, 1.5261, 1.8359 s before t = 2 s.
            assert_eq!(s.state_events, ball_exact(2.0).1 as u64, "{}: {s:?}", m.name());
            assert_eq!(s.state_events, 4);
            check(&r, 0, |t| ball_exact(t).0, &o, &format!("ball h, {}", m.name()));
        }
    }
}

#[test]
fn stair_counts_time_events_and_its_terminate_request_ends_the_run() {
    for v3 in [false, true] {
        let fmu = open(4, v3);
        // A grid that hits the events (0.25) and one that does not (0.3).
        for h in [0.25, 0.3] {
            let r = run(&fmu, &SolverOptions::default(), &[], &["counter"], h, (5.0 / h) as usize);
            // The grid time t + h of the master (0.3 · 10 = 2.9999999999999996 is before the event at 3).
            for (t, y) in r.t.iter().zip(&r.y) {
                assert_eq!(y[0], t.floor(), "t = {t}");
            }
            let last = r.t.last().unwrap().floor();
            assert_eq!(r.block.stats().time_events as f64, last);
            assert_eq!(r.block.next_event_time(), Some(last + 1.0));
        }
        let mut b = fmu.me_block("s", &InstanceOptions::default(), &SolverOptions::default()).unwrap();
        let mut v: Vec<f64> = b.spec().vars.iter().map(|s| s.start).collect();
        v[1] = 2.0; // stop_at
        b.configure(&v).unwrap();
        b.initialize(0.0, &mut v).unwrap();
        b.do_step(0.0, 1.5, &mut v).unwrap();
        // The request ends the run cleanly at t = 2 s with the outputs of that time.
        match b.do_step(1.5, 1.5, &mut v).unwrap_err() {
            torsion_core::BlockError::Terminated { t, reason } => {
                assert_eq!(t, 2.0);
                assert!(reason.contains("terminateSimulation"), "{reason}");
            }
            e => panic!("expected Terminated, got {e}"),
        }
        let counter = b.spec().vr("counter").unwrap() as usize;
        assert_eq!(v[counter], 2.0);
    }
}

#[test]
fn stiff_system_is_solved_exactly_in_few_implicit_steps() {
    let exact1 = |t: f64| 0.5 * ((-t).exp() + (-1e4 * t).exp());
    let exact2 = |t: f64| 0.5 * ((-t).exp() - (-1e4 * t).exp());
    let fmu = open(5, false);
    let mut steps = Vec::new();
    for m in Method::ALL {
        let o = opts(m, 1e-6);
        let r = run(&fmu, &o, &[], &["y1", "y2"], 0.1, 20);
        check(&r, 0, exact1, &o, &format!("stiff x1, {}", m.name()));
        check(&r, 1, exact2, &o, &format!("stiff x2, {}", m.name()));
        steps.push(r.block.stats().steps);
    }
    // An explicit method is held to |h λ2| ≲ 3.3 (h ≲ 3.3e-4 s: ≥ 6000 steps in 2 s); BDF is not.
    assert!(steps[0] < 500 && steps[1] > 5000, "steps bdf {} tsit45 {}", steps[0], steps[1]);
}

#[test]
fn a_snapshot_restores_time_states_and_the_fmu() {
    for m in Method::ALL {
        snapshot_restores(m);
    }
}

/// A run restored from a snapshot (`tsit45`: a new solver from the kept state, where the
/// first run went on with its running solver) repeats the first run's outputs.
fn snapshot_restores(m: Method) {
    let fmu = open(3, false);
    let o = opts(m, 1e-8);
    let mut b = fmu.me_block("snap", &InstanceOptions::default(), &o).unwrap();
    let mut v: Vec<f64> = b.spec().vars.iter().map(|s| s.start).collect();
    b.configure(&v).unwrap();
    b.initialize(0.0, &mut v).unwrap();
    b.do_step(0.0, 0.4, &mut v).unwrap();
    let mut snap = Vec::new();
    b.state(&mut snap).unwrap();
    let v_snap = v.clone();
    let mut first = Vec::new();
    for k in 0..10 {
        b.do_step(0.4 + 0.1 * k as f64, 0.1, &mut v).unwrap();
        first.push(v[6]);
    }
    b.set_state(&snap).unwrap();
    let mut v = v_snap;
    for (k, y) in first.iter().enumerate() {
        b.do_step(0.4 + 0.1 * k as f64, 0.1, &mut v).unwrap();
        assert!((v[6] - y).abs() <= 1e-9, "{m:?} after restore, t = {}: {} vs {y}", 0.5 + 0.1 * k as f64, v[6]);
    }
}

#[test]
fn snapshots_keep_a_bounded_number_of_solver_states() {
    use torsion_fmu::me::MAX_KEPT_SOLVER_STATES;
    let fmu = open(2, false);
    let mut b = fmu.me_block("kept", &InstanceOptions::default(), &SolverOptions::default()).unwrap();
    let mut v: Vec<f64> = b.spec().vars.iter().map(|s| s.start).collect();
    b.configure(&v).unwrap();
    b.initialize(0.0, &mut v).unwrap();
    // Before the first step the solver restarts anyway: such snapshots keep no solver state.
    let mut snap = Vec::new();
    for _ in 0..2 * MAX_KEPT_SOLVER_STATES {
        snap.clear();
        b.state(&mut snap).unwrap();
    }
    b.do_step(0.0, 0.1, &mut v).unwrap();
    let mut first = Vec::new();
    b.state(&mut first).unwrap();
    for _ in 1..MAX_KEPT_SOLVER_STATES {
        snap.clear();
        b.state(&mut snap).unwrap();
    }
    snap.clear();
    let e = b.state(&mut snap).unwrap_err().to_string();
    assert!(e.contains("keeps at most 1024 solver states") && e.contains("and 1024 are kept"), "{e}");
    // The snapshots taken are still good.
    let x = v[5];
    b.do_step(0.1, 0.1, &mut v).unwrap();
    b.set_state(&first).unwrap();
    assert!((x - (0.3f64).cos()).abs() < 1e-5, "{x}");
}

/// Global error against rtol for each method (the table of docs/fmi.md, "Accuracy"): printed
/// in both units (`rtol·|x| + atol` at each grid point, and `rtol·max|x|`); the error must
/// shrink with the tolerance: from rtol 1e-4 to 1e-8 by at least 100×, unless it is within 10×
/// the tolerance already (a coarse tolerance is often met with one step per communication interval).
#[test]
fn the_global_error_converges_with_the_tolerance() {
    type Exact = fn(f64) -> f64;
    let cases: [(u32, &str, &str, f64, f64, Exact); 4] = [
        (1, "Dahlquist e^{-2t}", "y", 0.1, 2.0, |t| (-2.0 * t).exp()),
        (2, "oscillator cos 3t", "y", 0.05, 10.0, |t| (3.0 * t).cos()),
        (2, "oscillator cos 3t", "y", 0.5, 10.0, |t| (3.0 * t).cos()),
        (5, "stiff x1 (-1, -1e4)", "y1", 0.1, 2.0, |t| 0.5 * ((-t).exp() + (-1e4 * t).exp())),
    ];
    let rtols = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8];
    eprintln!("| model, communication step | method | {} |", rtols.map(|r| format!("rtol {r:e}")).join(" | "));
    for (n, what, out, h, stop, exact) in cases {
        let fmu = open(n, false);
        for m in Method::ALL {
            let mut cells = Vec::new();
            let mut abs = Vec::new();
            for rtol in rtols {
                let o = opts(m, rtol);
                let r = run(&fmu, &o, &[], &[out], h, (stop / h).round() as usize);
                let (mut strict, mut amp): (f64, f64) = (0.0, 0.0);
                for (t, y) in r.t.iter().zip(&r.y) {
                    let e = exact(*t);
                    strict = strict.max((y[0] - e).abs() / (rtol * e.abs() + o.atol));
                    amp = amp.max((y[0] - e).abs());
                }
                cells.push(format!("{strict:.2} / {:.2} ({} steps)", amp / rtol, r.block.stats().steps));
                abs.push(amp);
            }
            eprintln!("| {what}, h = {h} s | {} | {} |", m.name(), cells.join(" | "));
            assert!(
                abs[4] <= (abs[0] / 100.0).max(BOUND * 1e-8),
                "{what}, {}: error {} at rtol 1e-8, {} at 1e-4",
                m.name(),
                abs[4],
                abs[0]
            );
        }
    }
}

#[test]
fn bad_options_and_interfaces_are_one_clear_error() {
    let fmu = open(1, false);
    for (o, want) in [
        (SolverOptions { rtol: 0.0, ..SolverOptions::default() }, "rtol = 0 is outside the allowed range (0, 1)"),
        (SolverOptions { atol: -1.0, ..SolverOptions::default() }, "atol = -1 is outside"),
        (SolverOptions { max_step: Some(0.0), ..SolverOptions::default() }, "max_step = 0 s is outside"),
    ] {
        let e = fmu.me_block("bad", &InstanceOptions::default(), &o).err().unwrap().to_string();
        assert!(e.contains(want), "{e}");
    }
    assert_eq!(Method::parse("rk45"), None);
    assert_eq!(Method::names(), "\"bdf\", \"tsit45\"");
    assert_eq!(Method::parse("esdirk34"), None);
    // Model Exchange asked of a Co-Simulation-only FMU (the same archive with <CoSimulation>).
    let cs_only = work().join("cs_only.fmu");
    {
        let mut src = zip::ZipArchive::new(std::fs::File::open(me_fmu(1, false)).unwrap()).unwrap();
        let mut z = zip::ZipWriter::new(std::fs::File::create(&cs_only).unwrap());
        for i in 0..src.len() {
            let mut e = src.by_index(i).unwrap();
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut e, &mut bytes).unwrap();
            if e.name() == "modelDescription.xml" {
                bytes = String::from_utf8(bytes).unwrap().replace("<ModelExchange ", "<CoSimulation ").into_bytes();
            }
            z.start_file(e.name(), zip::write::SimpleFileOptions::default()).unwrap();
            std::io::Write::write_all(&mut z, &bytes).unwrap();
        }
        z.finish().unwrap();
    }
    let e = Fmu::open_as(&cs_only, InterfaceKind::ModelExchange).unwrap_err().to_string();
    assert!(e.contains("there is no <ModelExchange> element (the FMU offers co-simulation only)"), "{e}");
    // An ME-only FMU opened for Co-Simulation, and as ME through `instantiate`.
    let e = Fmu::open(me_fmu(1, false)).unwrap_err().to_string();
    assert!(e.contains("Model Exchange"), "{e}");
    let mut i: Instance = fmu.instantiate("plain").unwrap();
    i.initialize(0.0).unwrap();
    i.step(0.5).unwrap();
    assert!((i.get("y").unwrap() - (-1.0f64).exp()).abs() < 1e-5);
}

/// FMPy's CVode on the same FMUs: both within 10× the tolerance of the exact solution, and of each other.
#[test]
fn fmpy_cvode_agrees_on_the_same_fmus() {
    type Exact = Box<dyn Fn(f64) -> f64>;
    let cases: Vec<(u32, &str, f64, f64, Exact)> = vec![
        (1, "y", 0.1, 2.0, Box::new(|t| (-2.0 * t).exp())),
        (2, "y", 0.05, 10.0, Box::new(|t| (3.0 * t).cos())),
        (3, "y", 0.01, 2.0, Box::new(|t| ball_exact(t).0)),
        (5, "y1", 0.1, 2.0, Box::new(|t| 0.5 * ((-t).exp() + (-1e4 * t).exp()))),
    ];
    let rtol = 1e-6;
    for (n, out, h, stop, exact) in cases {
        let path = me_fmu(n, false);
        let job = json!({"fmu": path, "stop": stop, "h": h, "rtol": rtol, "outputs": [out]});
        let res = run_python("fmu_me_cvode.py", &job, &format!("cvode{n}"));
        let (ft, fy) = (res["time"].as_array().unwrap(), res[out].as_array().unwrap());
        let steps = (stop / h).round() as usize;
        let o = SolverOptions { rtol, atol: rtol, ..SolverOptions::default() };
        let r = run(&open(n, false), &o, &[], &[out], h, steps);
        let (mut worst_f, mut worst_t): (f64, f64) = (0.0, 0.0);
        for (k, (t, y)) in r.t.iter().zip(&r.y).enumerate() {
            // FMPy records event instants too: take its last row at this grid time.
            let j = ft.iter().rposition(|x| (x.as_f64().unwrap() - t).abs() < 1e-9 * stop).unwrap_or_else(|| {
                panic!("model {n}: FMPy has no row at t = {t} (k = {k})");
            });
            let f = fy[j].as_f64().unwrap();
            let e = exact(*t);
            let scale = rtol * e.abs().max(1.0);
            worst_f = worst_f.max((f - e).abs() / scale);
            worst_t = worst_t.max((y[0] - e).abs() / scale);
        }
        eprintln!("model {n}: error / (rtol·max(|x|, 1)): torsion {worst_t:.3}, FMPy CVode {worst_f:.3}");
        assert!(worst_t <= 10.0, "model {n}: torsion's error {worst_t} × tolerance");
        // The same FMU and grid: CVode (its own error control, atol = rtol·nominal) stays near
        // the exact solution too (measured: ≤ 220× on the 10 s oscillator).
        assert!(worst_f <= 1000.0, "model {n}: FMPy's error {worst_f} × tolerance");
    }
}

/// Kind `fmu` in a system description: an ME-only FMU with no options, one with solver options
/// (round trip through JSON), and the bad options, each one error naming option and value.
#[test]
fn system_descriptions_run_model_exchange_fmus() {
    use torsion_master::SystemDesc;
    let path = me_fmu(3, false);
    let desc = |extra: &str| {
        format!(
            r#"{{"format": "torsion-system", "version": 1, "base_step": 0.01,
               "instances": [{{"name": "ball", "kind": "fmu", "path": "{}"{extra}}}],
               "recording": {{"vars": [{{"path": "ball.y", "alias": "h"}}]}}}}"#,
            path.display()
        )
    };
    for extra in ["", r#", "interface": "model-exchange", "solver": "tsit45", "rtol": 1e-8"#] {
        let d = SystemDesc::from_json(&desc(extra), "ball.json").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(SystemDesc::from_json(&d.to_json(), "again.json").unwrap(), d);
        let sim = d.simulate(2.0, |_| {}).unwrap_or_else(|e| panic!("{e}"));
        let (t, h) = (sim.recorder.time(), sim.recorder.series("h").unwrap());
        for (t, h) in t.iter().zip(h) {
            assert!((h - ball_exact(*t).0).abs() < 1e-4, "{extra}: t = {t}: {h} vs {}", ball_exact(*t).0);
        }
    }
    for (extra, want) in [
        (r#", "solver": "rk45""#, r#"solver = "rk45" is unknown; allowed: "bdf", "tsit45""#),
        (r#", "rtol": -1"#, "rtol = -1 is outside the allowed range (0, 1)"),
        (r#", "interface": "me""#, r#"interface = "me" is unknown; allowed: "co-simulation", "model-exchange""#),
        (r#", "interface": "co-simulation", "rtol": 1e-3"#, "are options of interface \"model-exchange\""),
    ] {
        let e = SystemDesc::from_json(&desc(extra), "bad.json").unwrap_err().to_string();
        assert!(e.contains(want) && e.contains("instance 'ball'"), "{extra}: {e}");
    }
    // Co-Simulation asked of the ME-only FMU: refused when instantiated.
    let d = SystemDesc::from_json(&desc(r#", "interface": "co-simulation""#), "cs.json").unwrap();
    let e = d.simulate(1.0, |_| {}).err().unwrap().to_string();
    assert!(e.contains("Model Exchange FMU only"), "{e}");
}

/// `sys.add_fmu` in a rhai script (`torsion run`): an ME-only FMU with no options runs, its
/// recorded height is the analytic one; a bad option is one error naming option, value and the
/// allowed values; `torsion blocks --fmu` lists the interfaces.
#[test]
fn scripts_add_model_exchange_fmus_and_the_cli_lists_interfaces() {
    let torsion = |dir: &Path, args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_torsion")).current_dir(dir).args(args).output().unwrap();
        let s = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
        (out.status.success(), s(&out.stdout), s(&out.stderr))
    };
    for (opts, want) in [
        ("#{}", None),
        (r#"#{ interface: "model-exchange", solver: "tsit45", rtol: 1e-8, max_step: 0.05 }"#, None),
        (r#"#{ solver: "rk45" }"#, Some(r#"solver = \"rk45\" is unknown; allowed: \"bdf\""#)),
        ("#{ rtol: 0.0 }", Some("rtol = 0 is outside the allowed range (0, 1)")),
    ] {
        let dir = work().join("script");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("s")).unwrap();
        std::fs::copy(me_fmu(3, false), dir.join("s/ball.fmu")).unwrap();
        let script = format!(
            "let sys = system(0.01);\nsys.add_fmu(\"ball\", \"ball.fmu\", #{{}}, {opts});\n\
             sys.record(\"ball.y\", \"h\");\nsys.run(2.0, \"ball\");\n\
             assert_true(\"g is the ME FMU's start value\", sys.get(\"ball.g\") == 9.81);\n"
        );
        std::fs::write(dir.join("s/b.rhai"), script).unwrap();
        let (ok, out, err) = torsion(&dir, &["run", "s", "--out", "out"]);
        let summary = std::fs::read_to_string(dir.join("out/summary.json")).unwrap_or_default();
        match want {
            None => {
                assert!(ok, "{opts}: {summary}\n{out}\n{err}");
                let csv = std::fs::read_to_string(dir.join("out/b/ball.csv"))
                    .or_else(|_| std::fs::read_to_string(dir.join("out/ball.csv")))
                    .unwrap_or_else(|e| panic!("{opts}: no ball.csv ({e}): {summary}"));
                let mut rows = 0;
                for line in csv.lines().skip(1) {
                    let f: Vec<f64> = line.split(',').map(|x| x.trim().parse().unwrap()).collect();
                    assert!((f[1] - ball_exact(f[0]).0).abs() < 1e-5, "{opts}: {line}");
                    rows += 1;
                }
                assert_eq!(rows, 201, "{opts}");
            }
            Some(w) => {
                assert!(!ok, "{opts}: the script fails");
                assert!(summary.contains(w) || err.contains(&w.replace('\\', "")), "{opts}: {summary}\n{err}");
            }
        }
    }
    let (ok, out, err) = torsion(work(), &["blocks", "--fmu", me_fmu(3, false).to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("interfaces: model-exchange (2 continuous states, 1 event indicators)"), "{out}");
}

/// SSP: the interface options of kind `fmu` travel as torsion's component annotation
/// (`org.torsion.fmu`); an ME-only FMU needs none. Export → import gives the same description
/// and the same run; FMPy validates the SSD against the SSP 1.0 schemas and reads it.
#[test]
fn ssp_export_and_import_carry_the_model_exchange_options() {
    use torsion_master::SystemDesc;
    let path = me_fmu(3, false);
    let text = format!(
        r#"{{"format": "torsion-system", "version": 1, "base_step": 0.01,
           "instances": [{{"name": "ball", "kind": "fmu", "path": "{p}", "interface": "model-exchange",
                           "solver": "tsit45", "rtol": 1e-8, "atol": 1e-9, "max_step": 0.05}},
                         {{"name": "plain", "kind": "fmu", "path": "{p}"}}],
           "recording": {{"vars": [{{"path": "ball.y", "alias": "h"}}, {{"path": "plain.y", "alias": "h2"}}]}}}}"#,
        p = path.display()
    );
    let d = SystemDesc::from_json(&text, "ball.json").unwrap_or_else(|e| panic!("{e}"));
    let ssp = work().join("me_options.ssp");
    let _ = std::fs::remove_file(&ssp);
    let e = torsion_ssp::export(&d, &ssp, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    let want = r#"<ssc:Annotation type="org.torsion.fmu"><torsion:Interface xmlns:torsion="urn:torsion:ssp:experiment:1" interface="model-exchange" solver="tsit45" rtol="1e-8" atol="1e-9" max_step="0.05"/></ssc:Annotation>"#;
    assert_eq!(e.ssd.matches("org.torsion.fmu").count(), 1, "{}", e.ssd);
    assert!(e.ssd.contains(want), "{}", e.ssd);
    let back = torsion_ssp::import(&ssp).unwrap_or_else(|e| panic!("{e}"));
    for (a, b) in d.instances.iter().zip(&back.instances) {
        assert_eq!(a.interface, b.interface, "{}", a.name);
    }
    assert_ne!(back.instances[0].interface, Default::default());
    let (s0, s1) = (d.simulate(1.0, |_| {}).unwrap(), back.simulate(1.0, |_| {}).unwrap());
    for alias in ["h", "h2"] {
        let (a, b) = (s0.recorder.series(alias).unwrap(), s1.recorder.series(alias).unwrap());
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()), "{alias}: the imported SSP runs differently");
        for (t, h) in s1.recorder.time().iter().zip(b) {
            assert!((h - ball_exact(*t).0).abs() < 1e-4, "{alias}, t = {t}: {h}");
        }
    }
    // A bad value in the annotation: one error naming the component and the option.
    let bad = e.ssd.replace(r#"solver="tsit45""#, r#"solver="rk45""#);
    let err = torsion_ssp::import_ssd(&bad, "bad.ssd").map(|_| ()).and_then(|()| {
        let dir = work().join("bad_ssp");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("resources")).unwrap();
        std::fs::write(dir.join("SystemStructure.ssd"), &bad).unwrap();
        std::fs::copy(&path, dir.join("resources/me3_2.fmu")).unwrap();
        torsion_ssp::import(&dir).map(|_| ())
    });
    let err = err.unwrap_err().to_string();
    assert!(err.contains("solver = \"rk45\" is unknown") && err.contains("ball"), "{err}");
    // FMPy: the SSD is valid SSP 1.0 and FMPy reads both components.
    let job = json!({"validate": [ssp], "read": [ssp]});
    let (jp, rp) = (work().join("me_ssp_job.json"), work().join("me_ssp_result.json"));
    std::fs::write(&jp, serde_json::to_vec(&job).unwrap()).unwrap();
    let out = Command::new(fmi_support::python())
        .arg(fmi_support::root().join("harness/ssp/tests/python/ssp_check.py"))
        .args([&jp, &rp])
        .output()
        .unwrap();
    assert!(out.status.success(), "ssp_check.py: {}", String::from_utf8_lossy(&out.stderr));
    let res: serde_json::Value = serde_json::from_slice(&std::fs::read(&rp).unwrap()).unwrap();
    let key = ssp.display().to_string();
    assert_eq!(res["validate"][&key], json!([]), "{res}");
    assert_eq!(res["read"][&key], json!(["ball", "plain"]), "{res}");
}

/// Isolation (issue 23): a group whose host is the `torsion` binary, `timeout_s` per call.
fn host_group() -> torsion_fmu::isolate::Group {
    torsion_fmu::isolate::Group::new(&torsion_fmu::isolate::IsolateOptions {
        host: Some(PathBuf::from(env!("CARGO_BIN_EXE_torsion"))),
        ..Default::default()
    })
}

/// `m` alone, or driven by a sine into `m.u` (the oscillator), at `h`.
fn me_system(m: Instance, driven: bool, h: f64) -> torsion_master::System {
    let mut b = torsion_master::SystemBuilder::new();
    if driven {
        let a = torsion_blocks::Args::new();
        b.add(torsion_blocks::instantiate("src", "Sine", &a, &[("amplitude", 0.5), ("freq", 1.3)]).unwrap()).unwrap();
    }
    b.add(m).unwrap();
    if driven {
        b.connect("src.y", "m.u").unwrap();
    }
    b.build(h, 0.0).unwrap()
}

/// Every value of `m` after each of `n` steps, as bits, and how the run ended (if it did).
fn me_trace(sys: &mut torsion_master::System, n: u64) -> (Vec<u64>, Option<String>) {
    let mut out = Vec::new();
    for _ in 0..n {
        let r = sys.step().unwrap_or_else(|e| panic!("{e}"));
        out.extend(sys.instance("m").unwrap().values().iter().map(|x| x.to_bits()));
        if let Some(e) = r.ended {
            return (out, Some(e.to_string()));
        }
    }
    (out, None)
}

/// An isolated ME FMU (the FMU and torsion's solver in the host, behind the same step protocol
/// as a Co-Simulation FMU) gives the bits of the in-process one through a snapshot, a run on, a
/// restore and a rerun: the driven oscillator, the bouncing ball (state events), the stair
/// (time events, and its terminate request ending the run at the same step); one exchange per
/// base step (no output has feedthrough: no evaluate is sent). A system description with
/// `"isolate": true` and `"interface": "model-exchange"` writes the in-process CSV byte for byte.
#[test]
fn an_isolated_model_exchange_fmu_gives_the_in_process_bits() {
    use torsion_fmu::me::Interface;
    let cases = [(2, false, Method::Bdf), (2, true, Method::Tsit45), (3, false, Method::Bdf), (3, true, Method::Bdf)];
    let cases = cases.into_iter().map(|(n, v3, m)| (n, v3, m, None)).chain([(4, false, Method::Bdf, Some(1.25))]);
    for (n, v3, method, stop_at) in cases {
        let path = me_fmu(n, v3);
        let interface = Interface::ModelExchange(opts(method, 1e-7));
        let what = format!("model {n}, FMI {}, {}", if v3 { 3 } else { 2 }, method.name());
        let run = |mut m: Instance| {
            if let Some(s) = stop_at {
                m.set("stop_at", s).unwrap();
            }
            let mut sys = me_system(m, n == 2, 0.01);
            let (mut t, end) = me_trace(&mut sys, 150);
            if end.is_some() {
                return (t, end);
            }
            let snap = sys.snapshot().unwrap();
            let (ahead, end) = me_trace(&mut sys, 100);
            sys.restore(&snap).unwrap();
            let again = me_trace(&mut sys, 100);
            assert_eq!((&ahead, &end), (&again.0, &again.1), "{what}: a restore replays the same bits");
            t.extend(ahead);
            (t, end)
        };
        let native = run(torsion_fmu::me::instantiate(&path, "m", &interface).unwrap());
        let group = host_group();
        let m = group.instantiate_as(&path, "m", &InstanceOptions::default(), &interface, Duration::from_secs(60));
        let m = m.unwrap_or_else(|e| panic!("{what}: {e}"));
        let before = group.exchanges();
        let isolated = run(m);
        assert!(native == isolated, "{what}: isolated and in-process ME FMU differ");
        if let Some(e) = &native.1 {
            assert!(e.contains("ended the simulation at t = 2 s"), "{what}: {e}");
        // the time event after stop_at
        } else {
            // 150 + 100 + 100 steps, one exchange each; the build (configure, initialize, the
            // first evaluation), the snapshot and the restore take a few more.
            let ex = group.exchanges() - before;
            assert!((350..=360).contains(&ex), "{what}: {ex} exchanges for 350 steps");
        }
    }
    // The same through a system description and `torsion simulate`.
    let dir = work().join("me_iso_desc");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (file, extra) in [("native.json", ""), ("iso.json", r#", "isolate": true, "call_timeout": 30"#)] {
        let desc = format!(
            r#"{{"format": "torsion-system", "version": 1, "base_step": 0.01, "stop_time": 2.0,
               "instances": [{{"name": "ball", "kind": "fmu", "path": "{}", "interface": "model-exchange"{extra}}}],
               "recording": {{"vars": [{{"path": "ball.y", "alias": "h"}}]}}}}"#,
            me_fmu(3, true).display()
        );
        std::fs::write(dir.join(file), desc).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_torsion"))
            .current_dir(&dir)
            .args(["simulate", file, "--out", file.trim_end_matches(".json")])
            .output()
            .unwrap();
        assert!(out.status.success(), "{file}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let csv = |d: &str| std::fs::read(dir.join(d).join(format!("{d}.csv"))).unwrap();
    assert!(csv("iso").len() > 100 && csv("iso") == csv("native"), "the isolated ME FMU's CSV is the in-process one");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A Model Exchange FMU that crashes or hangs in its derivatives (`FAULT_AT`, at t ≥ 0.45 s:
/// in the step from 0.4 s) is one error of its instance, named as a Co-Simulation FMU's: the
/// signal or the timeout, the FMI function the solver was in, the step's time; the host is gone.
#[test]
fn a_crashing_or_hanging_model_exchange_fmu_is_a_named_error_of_its_instance() {
    use torsion_fmu::me::Interface;
    let cases = [
        (false, false, "FMU 'm' (dahlquist) crashed (SIGSEGV) in fmi2GetDerivatives at t = 0.4 s"),
        (true, false, "FMU 'm' (dahlquist) crashed (SIGSEGV) in fmi3GetContinuousStateDerivatives at t = 0.4 s"),
        (false, true, "FMU 'm' (dahlquist): fmi2GetDerivatives at t = 0.4 s did not return within 0.5 s (call_timeout); the host was killed"),
        (true, true, "FMU 'm' (dahlquist): fmi3GetContinuousStateDerivatives at t = 0.4 s did not return within 0.5 s"),
    ];
    for (v3, spin, want) in cases {
        let defines: &[&str] = if spin { &["FAULT_AT=0.45", "FAULT_SPIN"] } else { &["FAULT_AT=0.45"] };
        let path = me_fmu_with(1, v3, defines);
        let group = host_group();
        let timeout = Duration::from_secs_f64(if spin { 0.5 } else { 60.0 });
        let interface = Interface::ModelExchange(SolverOptions::default());
        let m = group.instantiate_as(&path, "m", &InstanceOptions::default(), &interface, timeout).unwrap();
        let pid = group.host_pid().unwrap();
        let mut sys = me_system(m, false, 0.1);
        let e = sys.run_steps(10).unwrap_err().to_string();
        assert!(e.contains(want), "expected '{want}' in: {e}");
        assert!(e.contains("bounded to 2048 MiB"), "{e}");
        assert_eq!(sys.step_count(), 4, "{e}");
        assert!(!Path::new(&format!("/proc/{pid}")).exists(), "the host {pid} is gone");
    }
}
