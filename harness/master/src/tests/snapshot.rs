//! Snapshot / restore of the whole system continues identically.

use super::*;

fn system() -> (System, Handle<Recorder>) {
    let (p, _) = probe("p", 0.01);
    let mut b = builder(
        vec![ramp("src", 2.0, 0.5), p, gain("g", 3.0), integ("x"), integ("y")],
        &[("src.y", "p.u"), ("p.y", "g.u"), ("g.y", "x.u"), ("p.z", "y.u")],
    );
    let rec = b.observe(Recorder::new().record("x.x", "x").record("y.x", "y").record("p.z", "z"));
    (b.build(1e-3, 0.0).unwrap(), rec)
}

#[test]
fn restore_mid_macro_step_continues_bit_identically() {
    let (mut a, rec) = system();
    a.run_steps(15).unwrap(); // p (rate 10) is in the middle of its macro step, with pending outputs
    let snap = a.snapshot().unwrap();
    a.run_steps(40).unwrap();
    let want = a.observer(rec).unwrap().clone();

    // the same system, rolled back
    a.restore(&snap).unwrap();
    assert_eq!(a.step_count(), 15);
    a.run_steps(40).unwrap();
    let got = a.observer(rec).unwrap();
    assert_eq!(got.steps(), want.steps());
    for c in ["x", "y", "z"] {
        assert_eq!(got.series(c), want.series(c), "{c}");
    }

    // a freshly built twin restored from the snapshot
    let (mut b, rec_b) = system();
    b.restore(&snap).unwrap();
    b.run_steps(40).unwrap();
    let r = b.observer(rec_b).unwrap();
    for c in ["x", "y", "z"] {
        assert_eq!(r.series(c).unwrap().last(), want.series(c).unwrap().last(), "{c}");
    }
    assert_eq!(b.time(), a.time());
}

#[test]
fn a_snapshot_of_another_system_is_rejected() {
    let (mut a, _) = system();
    let mut other = builder(vec![gain("g", 1.0)], &[]).build(0.1, 0.0).unwrap();
    let e = other.restore(&a.snapshot().unwrap()).unwrap_err();
    assert!(matches!(e, Error::SnapshotMismatch { .. }), "{e}");
    assert!(e.to_string().contains("src, p, g, x, y"), "{e}");
}
