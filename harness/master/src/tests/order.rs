//! Evaluation order from direct feedthrough, algebraic loops, independent paths.

use super::*;

#[test]
fn chain_inserted_in_reverse_evaluates_source_first_without_delay() {
    // sink <- g3 <- g2 <- g1 <- src, inserted sink-first: the schedule must still
    // evaluate g1, g2, g3 in that order so the sink sees 8·src at the same t.
    let mut b = builder(
        vec![integ("sink"), gain("g3", 2.0), gain("g2", 2.0), gain("g1", 2.0), ramp("src", 1.0, 0.5)],
        &[("src.y", "g1.u"), ("g1.y", "g2.u"), ("g2.y", "g3.u"), ("g3.y", "sink.u")],
    );
    let rec = b.observe(Recorder::new().record("src.y", "r").record("sink.u", "u").record("g3.y", "y3"));
    let mut sys = b.build(0.01, 0.0).unwrap();
    assert_eq!(sys.evaluation_order(), ["g1", "g2", "g3"]);
    sys.run_steps(50).unwrap();
    let r = sys.observer(rec).unwrap();
    assert_eq!(r.len(), 51);
    for j in 0..r.len() {
        let src = r.series("r").unwrap()[j];
        assert!((src - (0.5 + r.time()[j])).abs() < 1e-12, "source is the ramp at the same t");
        assert_eq!(r.series("y3").unwrap()[j], 8.0 * src, "row {j}");
        assert_eq!(r.series("u").unwrap()[j], 8.0 * src, "sink input at the same t, no delay (row {j})");
    }
}

#[test]
fn state_only_destination_before_its_source_gets_a_fresh_late_copy() {
    // integ has no feedthrough and comes first; its input comes from g, evaluated later.
    // Its do_step must still see g.y at t_k: x_K = sum_k h * 2 * t_k.
    let b = builder(vec![integ("x"), gain("g", 2.0), ramp("src", 1.0, 0.0)], &[("g.y", "x.u"), ("src.y", "g.u")]);
    let mut sys = b.build(0.1, 0.0).unwrap();
    sys.run_steps(10).unwrap();
    let mut x = 0.0;
    for k in 0..10u64 {
        x += 0.1 * (2.0 * (k as f64 * 0.1));
    }
    assert_eq!(sys.get("x.x").unwrap(), x);
    assert_eq!(sys.get("x.u").unwrap(), 2.0 * sys.get("src.y").unwrap());
}

#[test]
fn algebraic_loop_lists_instances_in_loop_order() {
    let b = builder(
        vec![gain("c", 1.0), ramp("src", 1.0, 0.0), gain("a", 1.0), gain("b", 1.0), integ("x")],
        &[("a.y", "b.u"), ("b.y", "c.u"), ("c.y", "a.u"), ("c.y", "x.u")],
    );
    // an acyclic part (src, x) does not hide the loop
    let e = b.build(0.1, 0.0).err().expect("a loop");
    match &e {
        Error::AlgebraicLoop { instances, path } => {
            assert_eq!(instances, &["c", "a", "b"]);
            assert_eq!(path, "c.y -> a.u, a.y -> b.u, b.y -> c.u");
        }
        other => panic!("{other}"),
    }
    let msg = e.to_string();
    assert!(msg.contains("c -> a -> b -> c"), "{msg}");
}

#[test]
fn self_loop_is_reported() {
    let b = builder(vec![gain("g", 0.5)], &[("g.y", "g.u")]);
    match b.build(0.1, 0.0) {
        Err(Error::AlgebraicLoop { instances, path }) => {
            assert_eq!(instances, ["g"]);
            assert_eq!(path, "g.y -> g.u");
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("a self loop through feedthrough must be rejected"),
    }
}

#[test]
fn two_independent_paths_do_not_make_a_false_loop() {
    // src -> A.u1 -> A.y1 -> B.u -> B.y -> A.u2 -> A.y2: a cycle A -> B -> A at
    // instance level, but not at variable level. A is evaluated twice.
    let mut b = builder(
        vec![two_path("A"), gain("B", 2.0), ramp("src", 1.0, 0.0)],
        &[("src.y", "A.u1"), ("A.y1", "B.u"), ("B.y", "A.u2")],
    );
    let rec = b.observe(Recorder::new().record("src.y", "s").record("A.y2", "y2").record("B.y", "b"));
    let mut sys = b.build(0.1, 0.0).unwrap();
    assert_eq!(sys.evaluation_order(), ["A", "B", "A"]);
    sys.run_steps(20).unwrap();
    let r = sys.observer(rec).unwrap();
    for j in 0..r.len() {
        let s = r.series("s").unwrap()[j];
        assert_eq!(r.series("b").unwrap()[j], 2.0 * (s + 1.0));
        assert_eq!(r.series("y2").unwrap()[j], 3.0 * 2.0 * (s + 1.0), "consistent at the same t (row {j})");
    }
}

#[test]
fn a_real_loop_through_one_path_is_found_with_its_variables() {
    let b = builder(vec![two_path("A"), gain("B", 2.0)], &[("A.y2", "B.u"), ("B.y", "A.u2")]);
    match b.build(0.1, 0.0) {
        Err(Error::AlgebraicLoop { instances, path }) => {
            assert_eq!(instances, ["A", "B"]);
            assert_eq!(path, "A.y2 -> B.u, B.y -> A.u2");
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("loop A.y2 -> B -> A.u2 must be rejected"),
    }
    // the other path of A is not on the loop: A.y1 -> B.u, B.y -> A.u2 is fine
    let b = builder(vec![two_path("A"), gain("B", 2.0)], &[("A.y1", "B.u"), ("B.y", "A.u2")]);
    assert!(b.build(0.1, 0.0).is_ok());
}

#[test]
fn jacobi_accepts_an_algebraic_loop() {
    // B.y = 0.5 (B.y + 1) with one step of delay per feedthrough block (two on the loop):
    // the error halves every two steps, B.y converges to 1.
    let mut b = builder(vec![two_path("A"), gain("B", 0.5)], &[("A.y1", "B.u"), ("B.y", "A.u1")]);
    b.coupling(Coupling::Jacobi);
    let mut sys = b.build(0.1, 0.0).unwrap();
    sys.run_steps(200).unwrap();
    assert!((sys.get("B.y").unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn observers_see_every_communication_point_once() {
    let mut b = builder(vec![ramp("src", 1.0, 0.0)], &[]);
    let obs = b.observe(FnObserver({
        let mut seen = Vec::new();
        move |k: u64, t: f64, v: &SystemView<'_>| {
            seen.push(k);
            assert_eq!(v.get("src.y")?, t);
            assert_eq!(seen, (0..=k).collect::<Vec<_>>());
            Ok(())
        }
    }));
    let mut sys = b.build(0.25, 1.0).unwrap();
    sys.run_steps(3).unwrap();
    sys.step().unwrap();
    assert!(sys.observer(obs).is_some());
    let late = sys
        .add_observer(FnObserver(|k: u64, _t: f64, _v: &SystemView<'_>| {
            assert!(k >= 4, "an observer added later starts at the current point");
            Ok(())
        }))
        .unwrap();
    sys.run_steps(2).unwrap();
    assert!(sys.take_observer(late).is_some());
    assert!(sys.observer(late).is_none(), "taken");
}
