//! Manipulators: scheduled sets, their timing per coupling, checked sets.

use super::*;

fn run(c: Coupling, sched: ScheduledSet) -> (Vec<f64>, Vec<f64>) {
    let mut b = builder(vec![ramp("src", 0.0, 1.0), gain("g", 2.0)], &[("src.y", "g.u")]);
    b.coupling(c);
    b.manipulate(sched);
    let rec = b.observe(Recorder::new().record("g.y", "y"));
    let mut sys = b.build(0.25, 0.0).unwrap();
    sys.run_until(2.0).unwrap();
    let r = sys.observer(rec).unwrap();
    (r.time().to_vec(), r.series("y").unwrap().to_vec())
}

#[test]
fn scheduled_retune_is_seen_at_its_time_in_gauss_seidel_and_one_step_later_in_jacobi() {
    let (t, y) = run(Coupling::GaussSeidel, ScheduledSet::new().at(1.0, "g.k", 5.0));
    for (t, y) in t.iter().zip(&y) {
        assert_eq!(*y, if *t < 1.0 { 2.0 } else { 5.0 }, "GS at t = {t}");
    }
    let (t, y) = run(Coupling::Jacobi, ScheduledSet::new().at(1.0, "g.k", 5.0));
    for (t, y) in t.iter().zip(&y) {
        assert_eq!(*y, if *t <= 1.0 { 2.0 } else { 5.0 }, "Jacobi at t = {t}");
    }
}

#[test]
fn scheduled_set_at_t0_applies_before_the_first_point_and_same_step_events_keep_order() {
    let (_, y) = run(Coupling::GaussSeidel, ScheduledSet::new().at(0.0, "g.k", 7.0).at(0.0, "g.k", 3.0));
    assert!(y.iter().all(|&y| y == 3.0), "{y:?}");
}

#[test]
fn scheduled_set_errors() {
    let build = |s: ScheduledSet| {
        let mut b = builder(vec![ramp("src", 0.0, 1.0), gain("g", 2.0)], &[("src.y", "g.u")]);
        b.manipulate(s);
        b.build(0.25, 0.0)
    };
    assert!(matches!(build(ScheduledSet::new().at(0.3, "g.k", 1.0)), Err(Error::OffGrid { .. })));
    assert!(matches!(build(ScheduledSet::new().at(-1.0, "g.k", 1.0)), Err(Error::InThePast { .. })));
    assert!(matches!(build(ScheduledSet::new().at(1.0, "g.q", 1.0)), Err(Error::UnknownVariable { .. })));
    // a connected input cannot be set; a fixed parameter cannot change while stepping
    let e = build(ScheduledSet::new().at(1.0, "g.u", 1.0)).map(|mut s| s.run_until(2.0)).unwrap().unwrap_err();
    assert!(matches!(&e, Error::ConnectedInput { input, from } if input == "g.u" && from == "src.y"), "{e}");
    let e = build(ScheduledSet::new().at(1.0, "src.a", 1.0)).map(|mut s| s.run_until(2.0)).unwrap().unwrap_err();
    assert!(matches!(&e, Error::Instance(torsion_core::Error::Forbidden { .. })), "{e}");
}

#[test]
fn events_fire_again_after_a_restore_to_an_earlier_step() {
    let mut b = builder(vec![ramp("src", 0.0, 1.0), gain("g", 2.0)], &[("src.y", "g.u")]);
    b.manipulate(ScheduledSet::new().at_step(3, "g.k", 5.0));
    let mut sys = b.build(0.25, 0.0).unwrap();
    sys.run_steps(1).unwrap();
    let snap = sys.snapshot().unwrap();
    sys.run_steps(4).unwrap();
    assert_eq!(sys.get("g.y").unwrap(), 5.0);
    sys.restore(&snap).unwrap();
    assert_eq!(sys.get("g.y").unwrap(), 2.0);
    sys.run_steps(1).unwrap();
    assert_eq!(sys.get("g.y").unwrap(), 2.0);
    sys.run_steps(1).unwrap();
    assert_eq!(sys.get("g.y").unwrap(), 5.0, "fired again at step 3");
}

#[test]
fn system_set_recomputes_the_point_in_gauss_seidel() {
    let mut sys =
        builder(vec![ramp("src", 0.0, 1.0), gain("g", 2.0), integ("x")], &[("src.y", "g.u")]).build(0.25, 0.0).unwrap();
    sys.set("g.k", 4.0).unwrap();
    assert_eq!(sys.get("g.y").unwrap(), 4.0, "consistent at once");
    sys.set("x.u", 2.0).unwrap();
    sys.run_steps(2).unwrap();
    assert_eq!(sys.get("x.x").unwrap(), 1.0);
    let e = sys.set("g.u", 1.0).unwrap_err();
    assert!(e.to_string().contains("'g.u' is connected from 'src.y'"), "{e}");
    let e = sys.set("g.k", f64::NAN).unwrap_err();
    assert!(matches!(e, Error::Instance(torsion_core::Error::OutOfRange { .. })), "{e}");
    let e = sys.set("x.x0", 1.0).unwrap_err();
    assert!(e.to_string().contains("'x0'"), "fixed parameter: {e}");
}

#[test]
fn a_closure_manipulator_added_later_runs_at_once_in_gauss_seidel() {
    let mut sys = builder(vec![ramp("src", 0.0, 1.0), gain("g", 2.0)], &[("src.y", "g.u")]).build(0.25, 0.0).unwrap();
    sys.run_steps(2).unwrap();
    let id = sys.resolve("g.k").unwrap();
    let h =
        sys.add_manipulator(FnManipulator(move |k: u64, _t: f64, s: &mut SystemMut<'_>| s.set(id, k as f64))).unwrap();
    assert_eq!(sys.get("g.y").unwrap(), 2.0, "k = 2 set and the point recomputed");
    sys.run_steps(3).unwrap();
    assert_eq!(sys.get("g.y").unwrap(), 5.0);
    assert!(sys.take_manipulator(h).is_some());
    sys.run_steps(1).unwrap();
    assert_eq!(sys.get("g.y").unwrap(), 5.0, "removed");
}
