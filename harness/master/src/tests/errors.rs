//! Every bad input gives its error variant, and the message names the facts;
//! non-finite values stop the run at the step where they appear.

use super::*;

fn two() -> SystemBuilder {
    builder(vec![ramp("src", 1.0, 0.0), gain("g", 2.0), gain("h", 1.0)], &[])
}

#[test]
fn unknown_instance_and_variable_list_what_exists() {
    let e = two().connect("nope.y", "g.u").err().unwrap();
    assert!(matches!(&e, Error::UnknownInstance { name, known } if name == "nope" && known == "src, g, h"), "{e}");
    assert!(e.to_string().contains("src, g, h"), "{e}");
    let e = two().connect("src.w", "g.u").err().unwrap();
    let msg = e.to_string();
    assert!(matches!(&e, Error::UnknownVariable { instance, .. } if instance == "src"), "{e}");
    assert!(msg.contains("'w'") && msg.contains("a, b, y") && msg.contains("Ramp"), "{msg}");
    let e = two().connect_vars(("g", "y"), ("h", "nothing")).err().unwrap();
    assert!(e.to_string().contains("k, u, y"), "{e}");
    assert!(matches!(two().rate("zz", 2).err().unwrap(), Error::UnknownInstance { .. }));
    assert!(matches!(two().connect("nodot", "g.u").err().unwrap(), Error::BadPath { .. }));
    assert!(matches!(two().set("g.zz", 1.0).err().unwrap(), Error::Instance(_)));
}

#[test]
fn causality_and_type_are_checked() {
    let e = two().connect("g.u", "h.u").err().unwrap();
    assert!(matches!(&e, Error::NotAnOutput { path, causality: torsion_core::Causality::Input } if path == "g.u"));
    assert!(e.to_string().contains("'g.u'") && e.to_string().contains("Input"), "{e}");
    let e = two().connect("src.y", "g.y").err().unwrap();
    assert!(matches!(&e, Error::NotAnInput { path, .. } if path == "g.y"), "{e}");
    let e = two().connect("src.y", "g.k").err().unwrap();
    assert!(e.to_string().contains("Parameter"), "{e}");

    let mut b = builder(vec![typed("t"), gain("g", 1.0)], &[]);
    let e = b.connect("t.yb", "g.u").err().unwrap();
    assert!(
        matches!(
            &e,
            Error::TypeMismatch { src_ty: torsion_core::VarType::Boolean, dst_ty: torsion_core::VarType::Real, .. }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("'t.yb' (Boolean)") && e.to_string().contains("'g.u' (Real)"), "{e}");
    assert!(matches!(b.connect("g.y", "t.ui").err().unwrap(), Error::TypeMismatch { .. }), "Real -> Integer");
    assert!(matches!(b.connect("t.yi", "t.ub").err().unwrap(), Error::TypeMismatch { .. }), "Integer -> Boolean");
    // Integer -> Real is allowed; Boolean -> Boolean too
    b.connect("t.yi", "g.u").unwrap();
    b.connect("t.yb", "t.ub").unwrap();
    let sys = b.build(0.1, 0.0).unwrap();
    assert_eq!(sys.get("g.y").unwrap(), 3.0);
}

#[test]
fn an_input_driven_twice_names_both_sources() {
    let mut b = two();
    b.connect("src.y", "h.u").unwrap();
    let e = b.connect("g.y", "h.u").err().unwrap();
    assert!(
        matches!(&e, Error::DrivenTwice { input, first, second }
        if input == "h.u" && first == "src.y" && second == "g.y"),
        "{e}"
    );
    assert!(e.to_string().contains("'src.y'") && e.to_string().contains("'g.y'"), "{e}");
}

#[test]
fn unconnected_inputs_without_start_value_are_listed() {
    let e = builder(vec![sink("s1"), gain("g", 1.0), sink("s2")], &[]).build(0.1, 0.0).err().unwrap();
    assert!(matches!(&e, Error::Unconnected { inputs } if inputs == &["s1.u", "s2.u"]), "{e}");
    assert!(e.to_string().contains("s1.u, s2.u"), "{e}");
    let ok = builder(vec![sink("s1"), gain("g", 1.0)], &[("g.y", "s1.u")]).build(0.1, 0.0);
    assert!(ok.is_ok());
}

#[test]
fn base_step_start_time_names_and_phases_are_checked() {
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = two().build(h, 0.0).err().unwrap();
        assert!(matches!(e, Error::BadBaseStep { .. }), "h = {h}: {e}");
    }
    assert!(matches!(two().build(0.1, f64::NAN).err().unwrap(), Error::BadStartTime { .. }));
    let e = two().add(gain("g", 1.0)).err().unwrap();
    assert!(matches!(&e, Error::DuplicateInstance { name } if name == "g"), "{e}");
    assert!(matches!(two().add(gain("a.b", 1.0)).err().unwrap(), Error::BadInstanceName { .. }));
    assert!(matches!(two().add(gain("", 1.0)).err().unwrap(), Error::BadInstanceName { .. }));
    let mut used = gain("u", 1.0);
    used.initialize(0.0).unwrap();
    assert!(matches!(two().add(used).err().unwrap(), Error::NotInstantiated { .. }));
    assert!(matches!(two().rate("g", 0).err().unwrap(), Error::BadRate { multiple: 0, .. }));
}

#[test]
fn nan_from_do_step_stops_the_run_where_it_leaves_its_instance() {
    let (t0, h) = (1.0, 0.5);
    let mut b = builder(vec![integ("x"), bad("bad", 7.0)], &[("bad.y", "x.u")]);
    let rec = b.observe(Recorder::new().record("bad.y", "y"));
    let mut sys = b.build(h, t0).unwrap();
    let snap = sys.snapshot().unwrap();
    let e = sys.run_until(10.0).unwrap_err();
    match &e {
        Error::NonFinite { instance, var, value, time, step, during, .. } => {
            assert_eq!((instance.as_str(), var.as_str(), *during), ("bad", "y", "do_step"));
            assert!(value.is_nan());
            assert_eq!(*step, 6, "the 7th do_step, from t_6");
            assert_eq!(*time, t0 + 7.0 * h, "value at t_7");
        }
        other => panic!("{other}"),
    }
    let msg = e.to_string();
    assert!(msg.contains("'bad'") && msg.contains("y = NaN") && msg.contains("t = 4.5"), "{msg}");
    // the 7th step was taken; its NaN was refused by the connection bad.y -> x.u at t_7
    assert_eq!(sys.step_count(), 7);
    assert_eq!(sys.instance("bad").unwrap().phase(), torsion_core::Phase::Failed);
    assert_eq!(sys.get("x.u").unwrap(), 6.0, "x.u keeps the last finite value");
    assert!(sys.observer(rec).unwrap().series("y").unwrap().iter().all(|y| y.is_finite()), "no NaN recorded");
    assert!(matches!(sys.step(), Err(Error::Failed { step: 7, .. })));
    assert!(matches!(sys.set("x.u", 1.0), Err(Error::Failed { .. })));
    // rollback clears the failure
    sys.restore(&snap).unwrap();
    sys.run_steps(3).unwrap();
    assert_eq!(sys.get("bad.y").unwrap(), 3.0);
}

#[test]
fn nan_from_evaluate_is_caught_at_its_communication_point_when_connected_or_recorded() {
    // u_k = 0.35 - 0.1 k is first negative at k = 4: sq.y = sqrt(u) is NaN at t_4
    let expect = |e: Error| match e {
        Error::NonFinite { instance, var, time, step, during, .. } => {
            assert_eq!((instance.as_str(), var.as_str(), during, step), ("sq", "y", "evaluate", 4));
            assert_eq!(time, 0.0 + 4.0 * 0.1);
        }
        other => panic!("{other}"),
    };
    let connected =
        builder(vec![ramp("src", -1.0, 0.35), sqrt("sq"), integ("x")], &[("src.y", "sq.u"), ("sq.y", "x.u")]);
    let mut sys = connected.build(0.1, 0.0).unwrap();
    expect(sys.run_steps(10).unwrap_err());
    assert_eq!(sys.step_count(), 4);

    let mut recorded = builder(vec![ramp("src", -1.0, 0.35), sqrt("sq")], &[("src.y", "sq.u")]);
    let rec = recorded.observe(Recorder::new().record("sq.y", "y"));
    let mut sys = recorded.build(0.1, 0.0).unwrap();
    expect(sys.run_steps(10).unwrap_err());
    assert_eq!(sys.observer(rec).unwrap().len(), 4, "rows t_0..t_3, the NaN row is not recorded");
}

#[test]
fn nan_nobody_reads_is_caught_by_the_end_of_run_check() {
    // sq.y is neither connected nor recorded: it is NaN from t_4 on and is found when the
    // run call ends (docs/architecture.md, "Errors"): at once for single steps.
    let b = || builder(vec![ramp("src", -1.0, 0.35), sqrt("sq")], &[("src.y", "sq.u")]);
    let mut sys = b().build(0.1, 0.0).unwrap();
    match sys.run_steps(10).unwrap_err() {
        Error::NonFinite { instance, var, value, step, during, .. } => {
            assert_eq!((instance.as_str(), var.as_str(), during, step), ("sq", "y", "the end-of-run check", 10));
            assert!(value.is_nan());
        }
        other => panic!("{other}"),
    }
    assert!(matches!(sys.step(), Err(Error::Failed { step: 10, .. })));
    let mut sys = b().build(0.1, 0.0).unwrap();
    let mut k = 0;
    let e = loop {
        match sys.step() {
            Ok(_) => k += 1,
            Err(e) => break e,
        }
    };
    assert_eq!(k, 3, "steps to t_1..t_3 succeed");
    assert!(matches!(e, Error::NonFinite { step: 4, .. }), "{e}");
}

#[test]
fn nan_at_initialization_is_reported() {
    let mut b = builder(vec![sqrt("sq")], &[]);
    b.set("sq.u", -1.0).unwrap();
    match b.build(0.1, 2.0).err().unwrap() {
        Error::NonFinite { instance, var, time, during, .. } => {
            assert_eq!((instance.as_str(), var.as_str(), during, time), ("sq", "y", "initialization", 2.0));
        }
        other => panic!("{other}"),
    }
}

#[test]
fn terminate_ends_stepping_and_terminates_every_instance_once() {
    let mut sys = two().build(0.1, 0.0).unwrap();
    sys.run_steps(3).unwrap();
    sys.terminate().unwrap();
    for name in ["src", "g", "h"] {
        assert_eq!(sys.instance(name).unwrap().phase(), torsion_core::Phase::Terminated, "{name}");
    }
    assert!(matches!(sys.step(), Err(Error::Terminated)));
    assert!(matches!(sys.run_until(1.0), Err(Error::Terminated)));
    assert!(matches!(sys.set("g.k", 3.0), Err(Error::Terminated)));
    assert!(matches!(sys.terminate(), Err(Error::Terminated)));
    assert_eq!(sys.step_count(), 3, "nothing stepped after terminate");
}

#[test]
fn a_block_error_in_the_master_s_do_step_names_the_instance_and_fails_it() {
    // bad's 4th do_step fails: at k = 3 at rate 1, at k = 6 at rate 2 (do_steps at k = 0, 2, 4, 6).
    // x is inserted first, so it has already stepped from t_k when bad fails.
    let h = 0.25;
    for (rate, k) in [(1, 3u64), (2, 6)] {
        let mut failing = bad("bad", 1e9);
        failing.set("fail_at", 4.0).unwrap();
        let mut b = builder(vec![integ("x"), failing], &[("bad.y", "x.u")]);
        b.rate("bad", rate).unwrap();
        let mut sys = b.build(h, 0.0).unwrap();
        match sys.run_steps(100).unwrap_err() {
            Error::Instance(torsion_core::Error::Block { instance, kind, time, source }) => {
                assert_eq!((instance.as_str(), kind.as_str(), time), ("bad", "Bad", k as f64 * h), "rate {rate}");
                assert_eq!(source.to_string(), "do_step number 4 refused", "rate {rate}");
            }
            other => panic!("rate {rate}: {other}"),
        }
        let (failed, x) = (sys.instance("bad").unwrap(), sys.instance("x").unwrap());
        assert_eq!(failed.phase(), torsion_core::Phase::Failed, "rate {rate}");
        assert_eq!(failed.time(), k as f64 * h, "rate {rate}: the failed instance stays at the start of its step");
        assert_eq!((x.phase(), x.time()), (torsion_core::Phase::Stepping, (k + 1) as f64 * h), "rate {rate}");
        assert_eq!(sys.step_count(), k, "rate {rate}: the failed step is not counted");
        assert!(matches!(sys.step(), Err(Error::Failed { step, .. }) if step == k), "rate {rate}");
    }
}

#[test]
fn nan_from_a_slow_instance_names_its_macro_step_in_both_couplings() {
    // bad at rate 2 takes do_steps at k = 0, 2, 4, ...; its 7th (from t_12) gives NaN, published
    // at k = 14 and refused by the connection into x.u there
    for coupling in [Coupling::GaussSeidel, Coupling::Jacobi] {
        let mut b = builder(vec![integ("x"), bad("bad", 7.0)], &[("bad.y", "x.u")]);
        b.rate("bad", 2).unwrap();
        b.coupling(coupling);
        let mut sys = b.build(0.5, 0.0).unwrap();
        match sys.run_steps(100).unwrap_err() {
            Error::NonFinite { instance, var, time, step, during, .. } => {
                assert_eq!(
                    (instance.as_str(), var.as_str(), during, step),
                    ("bad", "y", "do_step", 12),
                    "{coupling:?}"
                );
                assert_eq!(time, 14.0 * 0.5, "{coupling:?}");
            }
            other => panic!("{coupling:?}: {other}"),
        }
        assert_eq!(sys.step_count(), 14, "{coupling:?}");
    }
}

/// The `(instance, var, during, step, time)` of a `NonFinite` error.
fn nan_facts(e: Error) -> (String, String, &'static str, u64, f64) {
    match e {
        Error::NonFinite { instance, var, during, step, time, .. } => (instance, var, during, step, time),
        other => panic!("{other}"),
    }
}

#[test]
fn nan_into_a_slow_reader_is_refused_at_its_step_not_at_the_reader_s_sample() {
    // bad (rate 1) is NaN after its 3rd do_step (from t_2); the probe reads it only every 10th
    // step (Ts = 10 h), but the connection is looked at every base step
    for coupling in [Coupling::GaussSeidel, Coupling::Jacobi] {
        let (p, _) = probe("p", 1.0);
        let mut b = builder(vec![bad("bad", 3.0), p], &[("bad.y", "p.u")]);
        b.coupling(coupling);
        let mut sys = b.build(0.1, 0.0).unwrap();
        assert_eq!(sys.rate("p"), Some(10));
        let (i, v, during, step, time) = nan_facts(sys.run_steps(50).unwrap_err());
        assert_eq!((i.as_str(), v.as_str(), during, step), ("bad", "y", "do_step", 2), "{coupling:?}");
        assert!((time - 0.3).abs() < 1e-12, "{coupling:?}: {time}");
        assert_eq!(sys.step_count(), 3, "{coupling:?}");
    }
}

#[test]
fn nan_in_a_decimated_recording_is_found_at_its_step() {
    let mut b = builder(vec![bad("bad", 3.0)], &[]);
    let rec = b.observe(Recorder::new().every(5).record("bad.y", "y"));
    let mut sys = b.build(0.1, 0.0).unwrap();
    let (_, _, during, step, _) = nan_facts(sys.run_steps(50).unwrap_err());
    assert_eq!((during, step), ("do_step", 2));
    assert_eq!(sys.observer(rec).unwrap().steps(), &[0], "only the row at t_0 (every 5th)");
}

#[test]
fn nan_kept_aside_by_a_slow_instance_is_found_when_the_run_call_ends() {
    // bad at rate 4: its first do_step (from t_0, to t_4) gives NaN, kept aside until k = 4;
    // a run call ending at k = 2 must not return Ok
    let mut b = builder(vec![bad("bad", 1.0), integ("x")], &[("bad.y", "x.u")]);
    b.rate("bad", 4).unwrap();
    let mut sys = b.build(0.1, 0.0).unwrap();
    let (i, v, during, step, time) = nan_facts(sys.run_steps(2).unwrap_err());
    assert_eq!((i.as_str(), v.as_str(), during, step), ("bad", "y", "do_step", 0));
    assert!((time - 0.4).abs() < 1e-12, "the value belongs to t_4: {time}");
    assert!(matches!(sys.step(), Err(Error::Failed { .. })));
}

#[test]
fn a_set_that_makes_an_unread_output_non_finite_is_refused() {
    let mut sys = builder(vec![sqrt("sq")], &[]).build(0.1, 0.0).unwrap();
    sys.run_steps(2).unwrap();
    let (i, v, during, step, _) = nan_facts(sys.set("sq.u", -1.0).unwrap_err());
    assert_eq!((i.as_str(), v.as_str(), during, step), ("sq", "y", "the end-of-run check", 2));
    assert_eq!(sys.instance("sq").unwrap().phase(), torsion_core::Phase::Failed);
    assert!(matches!(sys.step(), Err(Error::Failed { step: 2, .. })));
}
