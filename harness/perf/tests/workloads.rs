//! The benchmark workloads compute what they claim: the hand-fused loops reproduce the master bit
//! for bit (inside and at the torque limit), the experiment stays clear of the torque limit, the
//! recorded torque columns are the controller's output before and after its limit, the linear
//! loop is linear, the sweep grid and metrics are right, and the backlash and chain systems obey
//! their physics.

use torsion_design::Controller;
use torsion_experiments::workloads::{backlash_bench, for_q, linear_desc, paper_ip, steps, T_END};
use torsion_experiments::Experiment;
use torsion_master::Recorder;
use torsion_perf::experiment::inertia_chain;
use torsion_perf::fused;
use torsion_perf::sweep::{self, Config, StepMetrics};

/// Run the description of `e` over [`T_END`] with its recorder.
fn recorded(e: &Experiment) -> Recorder {
    let d = e.desc().unwrap();
    d.simulate(T_END, |_| {}).unwrap().recorder
}

/// Every loop of `fused` that handles `e`'s controller against the master, over `n` steps.
fn all_loops_match_the_master(e: &Experiment, n: u64) {
    let m = fused::master(e, n).unwrap();
    if e.controller == Controller::Ip {
        assert_eq!(fused::equations(e, n).unwrap(), m, "equations, {:?}", e.controller);
    }
    assert_eq!(fused::blocks(e, n).unwrap(), m, "blocks, {:?}", e.controller);
    assert_eq!(fused::dyn_loop(e, n, false).unwrap(), m, "dyn, {:?}", e.controller);
    assert_eq!(fused::dyn_loop(e, n, true).unwrap(), m, "dyn-check, {:?}", e.controller);
    assert_eq!(fused::enum_loop(e, n).unwrap(), m, "enum, {:?}", e.controller);
    assert_eq!(fused::arena_loop(e, n).unwrap(), m, "arena, {:?}", e.controller);
}

#[test]
fn hand_fused_loops_reproduce_the_master_bit_for_bit() {
    // Same operations in the same order (fused module docs): equal f64s after 4000 steps of the
    // quantized (encoder) loop, where any difference would flip a count and grow.
    let e = paper_ip().unwrap();
    let n = steps(&e);
    assert_eq!(n, 4000);
    all_loops_match_the_master(&e, n);
    // A 200 rad/s step against a 1 N.m limit drives the controller into its limit: the clamp
    // and the anti-windup branch of every loop are exercised (checked on the master's recording).
    let big = Experiment { step: 200.0, limit: 1.0, ..e.clone() };
    let r = recorded(&big);
    let (tau, cmd) = (r.series("tau").unwrap(), r.series("tau_cmd").unwrap());
    assert!(tau.iter().filter(|t| t.abs() == big.limit).count() > 10, "the limit is never reached");
    assert!(cmd.iter().any(|c| c.abs() > big.limit));
    all_loops_match_the_master(&big, n);
    let mip = for_q(Controller::Mip, 0.6705).unwrap();
    all_loops_match_the_master(&mip, 1000);
    let g =
        Controller::Mipd.design(e.params.q).unwrap().gains.denormalize(e.params.jm, e.params.wa, e.params.q).unwrap();
    let mipd = Experiment::new(e.params, Controller::Mipd, g);
    all_loops_match_the_master(&mipd, 1000);
    assert!(fused::equations(&mip, 10).is_err(), "the equations are written for IP only");
    assert!(fused::blocks(&backlash_bench(0.0).unwrap(), 10).is_err(), "the loops are written for the two-mass layout");
    assert!(fused::arena_loop(&Experiment { encoder: false, ..e }, 10).is_err(), "and for encoder feedback");
}

#[test]
fn ip_bench_experiment_uses_the_paper_design_and_settles_clear_of_the_limit() {
    let e = paper_ip().unwrap();
    // 000 Sec. IV: bench (0, 5) has q = 0.2751; eq. 23 gains Kp* = 5/(4√2), Ki* = 1/4 and eqs. 7–10.
    let p = e.params;
    assert!((p.q - 0.2751).abs() < 5e-5);
    let k = p.jm / p.q;
    let g = e.gains;
    assert!((g.kp - 5.0 / (4.0 * 2f64.sqrt()) * k * p.wa).abs() < 1e-12 * g.kp);
    assert!((g.ki - 0.25 * k * p.wa.powi(2)).abs() < 1e-12 * g.ki);
    assert_eq!((e.controller, e.limit, e.h()), (Controller::Ip, 3.84, 1e-3));
    let r = recorded(&e);
    let (tau, cmd) = (r.series("tau").unwrap(), r.series("tau_cmd").unwrap());
    let peak = tau.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    assert!(peak < 0.5 * e.limit, "peak torque {peak} N.m: the step must stay clear of ±3.84");
    assert_eq!(tau, cmd, "never limited: the applied torque is the command");
    let wl = r.series("w_l").unwrap();
    assert!((wl.last().unwrap() - e.step).abs() < 0.02 * e.step, "w_l(4 s) = {}", wl.last().unwrap());
}

#[test]
fn tau_is_the_command_after_the_controllers_limit() {
    // `tau_cmd` = ctrl.u_unsat, `tau` = ctrl.u = clamp(tau_cmd, ±limit): with a step the loop
    // cannot follow without saturating, the two columns differ exactly where the command is
    // beyond the limit, and the applied torque sits at the limit there.
    let mut e = paper_ip().unwrap();
    e.step = 200.0;
    e.limit = 1.5;
    let r = recorded(&e);
    let (tau, cmd) = (r.series("tau").unwrap(), r.series("tau_cmd").unwrap());
    let mut limited = 0;
    for (t, c) in tau.iter().zip(cmd) {
        if c.abs() > e.limit {
            assert_eq!(*t, e.limit.copysign(*c));
            limited += 1;
        } else {
            assert_eq!(t, c);
        }
    }
    assert!(limited > 10, "{limited} limited samples");
}

#[test]
fn linear_loop_has_no_encoder_and_no_limit() {
    let e = paper_ip().unwrap();
    let d = linear_desc(&e).unwrap();
    let names: Vec<&str> = d.instances.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(names, ["ref", "ctrl", "plant"]);
    // linear: a 100 times larger step (far beyond the bench's limit) gives a 100 times larger
    // response, to rounding
    let w_l = |step: f64| {
        let d = linear_desc(&Experiment { step, ..e.clone() }).unwrap();
        d.simulate(1.0, |_| {}).unwrap().recorder.series("w_l").unwrap().to_vec()
    };
    let (small, large) = (w_l(10.0), w_l(1000.0));
    let scale = large.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let err = small.iter().zip(&large).map(|(a, b)| (100.0 * a - b).abs()).fold(0.0, f64::max);
    assert!(err < 1e-12 * scale, "deviation from linearity {err} (scale {scale})");
    assert!(scale > 100.0 * 10.0 * 0.9, "the large step is followed: max w_l {scale}");
}

#[test]
fn step_metrics_agree_with_the_recorded_series() {
    // Independent computation of the same figures from an in-memory recording.
    let e = for_q(Controller::Ip, 0.6705).unwrap();
    let d = e.desc().unwrap();
    let mut b = d.builder().unwrap();
    let rec = b.observe(d.recorder(4002));
    let met = b.observe(StepMetrics::new(e.step, 0.02));
    let mut sys = b.build(d.base_step, d.start_time).unwrap();
    sys.run_steps(steps(&e)).unwrap();
    let (r, m) = (sys.observer(rec).unwrap(), sys.observer(met).unwrap().metrics());
    let (t, wl, tau) = (r.time(), r.series("w_l").unwrap(), r.series("tau").unwrap());
    let max = wl.iter().cloned().fold(f64::MIN, f64::max);
    assert_eq!(m.overshoot_pct, (100.0 * (max - e.step) / e.step).max(0.0));
    let last_out = (0..t.len()).rev().find(|&i| (wl[i] - e.step).abs() > 0.02 * e.step).map_or(0.0, |i| t[i]);
    assert_eq!(m.settling_time, last_out);
    assert_eq!(m.peak_torque, tau.iter().fold(0.0f64, |a, x| a.max(x.abs())));
    assert_eq!(m.final_error, e.step - wl.last().unwrap());
    assert!(m.overshoot_pct > 0.0 && m.settling_time > 0.0, "IP at q = 0.6705 overshoots (000 Fig. 14c): {m:?}");
}

#[test]
fn sweep_grid_covers_both_ends_and_runs_every_point() {
    let cfg = Config { runs: 10, t_end: 1.0, threads: Some(2), ..Config::default() };
    assert_eq!(cfg.point(0), (Controller::Ip.kind(), 0.1));
    assert_eq!(cfg.point(1), (Controller::Mip.kind(), 0.1));
    assert_eq!(cfg.point(9).0, Controller::Mip.kind());
    assert!((cfg.point(9).1 - 0.9).abs() < 1e-15);
    let s = sweep::run(&cfg, None).unwrap();
    assert_eq!(s.runs.len(), 10);
    for r in &s.runs {
        let m = r.outcome.as_ref().unwrap_or_else(|e| panic!("{:?} at q = {}: {e}", r.ctrl, r.q));
        // the parallel run of each point is the run of that point alone (no state shared between runs)
        assert_eq!(m, &sweep::run_one(r.ctrl.parse().unwrap(), r.q, cfg.t_end).unwrap(), "{r:?}");
        assert!(m.peak_torque > 0.0, "{r:?}");
    }
    assert_eq!(s.steps, 10 * 1000);
    let text = s.summary();
    assert!(text.contains("10 runs") && text.contains("IP:") && text.contains("MIP:"), "{text}");
    for bad in [
        Config { runs: 0, ..Config::default() },
        Config { q_min: 0.0, ..Config::default() },
        Config { ctrls: vec![], ..Config::default() },
        Config { threads: Some(0), ..Config::default() },
    ] {
        assert!(matches!(sweep::run(&bad, None), Err(torsion_perf::Error::BadSweep { .. })), "{bad:?}");
    }
}

#[test]
fn mip_damps_better_than_ip_at_large_q_in_the_sweep_plant() {
    // 000 Fig. 14(c, d), q = 0.6705: m-IP clearly better damped than IP (load-speed overshoot).
    let ip = sweep::run_one(Controller::Ip, 0.6705, 4.0).unwrap();
    let mip = sweep::run_one(Controller::Mip, 0.6705, 4.0).unwrap();
    assert!(mip.overshoot_pct < 0.5 * ip.overshoot_pct, "IP {ip:?}, m-IP {mip:?}");
}

#[test]
fn chain_of_inertias_conserves_momentum_under_the_drive_torque() {
    // Shaft torques are equal and opposite over each step, so Σ J ω = τ t exactly up to rounding.
    let n = 5;
    let mut sys = inertia_chain(n).unwrap().build(1e-4, 0.0).unwrap();
    sys.run_steps(2000).unwrap();
    let p: f64 = (0..n).map(|i| 1e-3 * sys.get(&format!("m{i}.w")).unwrap()).sum();
    assert!((p - 0.1 * 0.2).abs() < 1e-12, "momentum {p}");
    assert_eq!(sys.instance_names().len(), 2 * n);
    assert!(inertia_chain(0).is_err());
}

#[test]
fn backlash_bench_without_gap_follows_the_two_mass_experiment() {
    // alpha = 0 and the stiff mesh (Km = 100 ks): the split layout is the two-mass plant up to the
    // 1 % mesh compliance and the first-order coupling error at h = 10 µs.
    let t = 0.5;
    let mut sys = backlash_bench(0.0).unwrap().desc().unwrap().build().unwrap();
    sys.run_until(t).unwrap();
    let e = paper_ip().unwrap();
    let mut two = e.desc().unwrap().build().unwrap();
    two.run_until(t).unwrap();
    let (a, b) = (sys.get("load.w").unwrap(), two.get("plant.w_l").unwrap());
    assert!((a - b).abs() < 0.05 * e.step, "split {a} vs two-mass {b}");
    assert_eq!(sys.rate("ctrl"), Some(100));
    // With a gap the gear starts inside it (contact 0, no mesh torque), then engages (contact ±1);
    // inside the gap it transmits no torque.
    let mut gap = backlash_bench(0.05).unwrap().desc().unwrap().build().unwrap();
    assert_eq!((gap.get("gear.contact").unwrap(), gap.get("gear.tau").unwrap()), (0.0, 0.0), "at rest, t = 0");
    let mut contacts = Vec::new();
    for _ in 0..200 {
        gap.run_steps(100).unwrap();
        let (contact, tau) = (gap.get("gear.contact").unwrap(), gap.get("gear.tau").unwrap());
        if contact == 0.0 {
            assert_eq!(tau, 0.0, "mesh torque inside the gap at t = {}", gap.time());
        }
        contacts.push(contact);
    }
    assert!(contacts.iter().any(|&c| c != 0.0), "the gear never engages: {contacts:?}");
}
