//! Time as an integer step count: no drift, end-time checks.

use super::*;

#[test]
fn a_million_steps_give_exactly_t0_plus_k_h() {
    let (t0, h) = (0.25, 1e-4);
    let mut b = builder(vec![integ("x")], &[]);
    b.set("x.u", 1.0).unwrap();
    let mut sys = b.build(h, t0).unwrap();
    let r = sys.run_steps(1_000_000).unwrap();
    assert_eq!(r.steps, 1_000_000);
    assert_eq!(sys.step_count(), 1_000_000);
    assert_eq!(sys.time(), t0 + 1_000_000_f64 * h);
    assert_eq!(r.time, sys.time());
    // an accumulated sum drifts; the step count does not
    let mut acc = t0;
    for _ in 0..1_000_000 {
        acc += h;
    }
    eprintln!("accumulated time drifts by {:e} s after 1e6 steps", acc - sys.time());
    // run_until to an exact grid point
    sys.run_until(t0 + 1_000_010.0 * h).unwrap();
    assert_eq!(sys.step_count(), 1_000_010);
    assert_eq!(sys.time(), t0 + 1_000_010_f64 * h);
}

#[test]
fn every_do_step_gets_t_k_from_the_formula() {
    let h = 0.1;
    let (p, log) = probe("p", h);
    let mut sys = builder(vec![p], &[]).build(h, -3.0).unwrap();
    sys.run_steps(1000).unwrap();
    let log = log.lock().unwrap();
    assert_eq!(log.len(), 1000);
    for (k, &(t, hh)) in log.iter().enumerate() {
        assert_eq!(t, -3.0 + (k as f64) * h);
        assert_eq!(hh, h);
    }
}

#[test]
fn run_until_rejects_off_grid_and_past_end_times() {
    let mut sys = builder(vec![integ("x")], &[]).build(0.1, 1.0).unwrap();
    match sys.run_until(1.25) {
        Err(e @ Error::OffGrid { .. }) => assert!(e.to_string().contains("1.25"), "{e}"),
        other => panic!("{other:?}"),
    }
    assert!(matches!(sys.run_until(0.5), Err(Error::InThePast { .. })));
    assert!(matches!(sys.run_until(f64::NAN), Err(Error::OffGrid { .. })));
    sys.run_until(1.3).unwrap();
    assert_eq!(sys.step_count(), 3);
    assert!(matches!(sys.run_until(1.2), Err(Error::InThePast { .. })));
    let r = sys.run_until(1.3).unwrap();
    assert_eq!(r.steps, 0, "t_end = now is a no-op");
    // within 1e-9 relative counts as on the grid
    sys.run_until(1.0 + 0.5 + 1e-13).unwrap();
    assert_eq!(sys.step_count(), 5);
}

#[test]
fn instances_and_their_snapshots_keep_the_master_s_time() {
    // Instance time = the communication point its last do_step ended at: t_k for rate 1; for the slow
    // probe (Ts = 3h) the end of its current macro step, t_{3⌈k/3⌉}, while its outputs still hold t_{3⌊k/3⌋}.
    let (t0, h) = (0.5, 0.1);
    let (p, _log) = probe("p", 3.0 * h);
    let mut sys = builder(vec![integ("x"), p], &[]).build(h, t0).unwrap();
    for instance in ["x", "p"] {
        assert_eq!(sys.instance(instance).unwrap().time(), t0, "{instance} at build");
    }
    for k in 1..=10u64 {
        sys.step().unwrap();
        let slow_end = t0 + (k.div_ceil(3) * 3) as f64 * h;
        assert_eq!(sys.instance("x").unwrap().time(), sys.time(), "x at k = {k}");
        assert_eq!(sys.instance("p").unwrap().time(), slow_end, "p at k = {k}");
        let snap = sys.snapshot().unwrap();
        assert_eq!((snap.instances[0].time, snap.instances[1].time), (sys.time(), slow_end), "snapshot at k = {k}");
    }
    // a restored snapshot brings the instances' time back with the step count
    let at_4 = {
        let mut s = builder(vec![integ("x"), probe("p", 3.0 * h).0], &[]).build(h, t0).unwrap();
        s.run_steps(4).unwrap();
        s.snapshot().unwrap()
    };
    sys.restore(&at_4).unwrap();
    assert_eq!((sys.instance("x").unwrap().time(), sys.instance("p").unwrap().time()), (sys.time(), t0 + 6.0 * h));
}
