//! Multi-rate timing: step multiples, sampled blocks, zero-order hold, publication.

use super::*;

#[test]
fn sampled_block_steps_every_10_with_10h_and_holds_its_output() {
    let h = 1e-3;
    let (p, log) = probe("p", 10.0 * h);
    let mut b = builder(vec![integ("x"), p, ramp("src", 1.0, 1.0)], &[("src.y", "p.u"), ("p.y", "x.u")]);
    let rec = b.observe(Recorder::new().record("p.y", "y").record("p.z", "z").record("x.u", "xu"));
    let mut sys = b.build(h, 0.0).unwrap();
    assert_eq!(sys.rate("p"), Some(10), "derived from the sample time");
    assert_eq!(sys.rate("x"), Some(1));
    sys.run_steps(35).unwrap();

    let t = |k: u64| 0.0 + (k as f64) * h;
    let got = log.lock().unwrap().clone();
    assert_eq!(got, vec![(t(0), 10.0 * h), (t(10), 10.0 * h), (t(20), 10.0 * h), (t(30), 10.0 * h)]);

    let r = sys.observer(rec).unwrap();
    let (y, z, xu) = (r.series("y").unwrap(), r.series("z").unwrap(), r.series("xu").unwrap());
    for k in 0..=35u64 {
        let j = k as usize;
        let sample = 10 * (k / 10);
        assert_eq!(y[j], 1.0 + t(sample), "y holds the sample of t_{sample} at k = {k}");
        assert_eq!(xu[j], y[j], "the fast integrator sees the held value");
        // z (state-only, u of the previous sample) is published at the end of the macro step
        let expect_z = if k < 10 { 0.0 } else { 1.0 + t(sample - 10) };
        assert_eq!(z[j], expect_z, "z at k = {k}");
    }
    // the fast integrator integrates the held value exactly (forward Euler over a constant)
    let mut x = 0.0;
    for k in 0..35u64 {
        x += h * (1.0 + t(10 * (k / 10)));
    }
    assert_eq!(sys.get("x.x").unwrap(), x);
    // analytic: 10h * sum_{j<3} (1 + 10 h j) + 5h (1 + 30 h)
    let exact = 10.0 * h * (3.0 + 10.0 * h * 3.0) + 5.0 * h * (1.0 + 30.0 * h);
    assert!((x - exact).abs() < 1e-15);
}

#[test]
fn explicit_rate_of_a_sampled_block_must_match_its_sample_time() {
    let (p, _) = probe("p", 0.01);
    let mut b = builder(vec![p], &[]);
    b.rate("p", 5).unwrap();
    match b.build(1e-3, 0.0) {
        Err(e @ Error::RateMismatch { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("'p'") && msg.contains("0.01") && msg.contains(" 5 ") && msg.contains("0.001"),
                "{msg}"
            );
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("rate 5 with Ts = 10 h must be rejected"),
    }
    let (p, _) = probe("p", 0.01);
    let mut b = builder(vec![p], &[]);
    b.rate("p", 10).unwrap();
    assert!(b.build(1e-3, 0.0).is_ok());
}

#[test]
fn sample_time_must_be_an_integer_multiple_of_the_base_step() {
    let (p, _) = probe("p", 2.5e-3);
    match builder(vec![p], &[]).build(1e-3, 0.0) {
        Err(Error::SampleTimeNotMultiple { instance, ts, base }) => {
            assert_eq!((instance.as_str(), ts, base), ("p", 2.5e-3, 1e-3));
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("Ts = 2.5 h must be rejected"),
    }
    let (p, _) = probe("p", 0.5e-3);
    assert!(matches!(builder(vec![p], &[]).build(1e-3, 0.0), Err(Error::SampleTimeNotMultiple { .. })));
}

#[test]
fn a_continuous_block_at_rate_4_takes_steps_of_4h_and_publishes_at_their_end() {
    let mut b = builder(vec![integ("x")], &[]);
    b.set("x.u", 1.0).unwrap();
    b.rate("x", 4).unwrap();
    let rec = b.observe(Recorder::new().record("x.x", "x"));
    let mut sys = b.build(0.5, 0.0).unwrap();
    sys.run_steps(9).unwrap();
    let x = sys.observer(rec).unwrap().series("x").unwrap().to_vec();
    assert_eq!(x, [0.0, 0.0, 0.0, 0.0, 2.0, 2.0, 2.0, 2.0, 4.0, 4.0]);
}

#[test]
fn non_harmonic_rates_gauss_seidel_samples_latest_jacobi_transfers_at_lcm() {
    // src at rate 2 (x = t), dst at rate 3 sampling it.
    let run = |c: Coupling| {
        let mut b = builder(vec![integ("src"), integ("dst")], &[("src.x", "dst.u")]);
        b.set("src.u", 1.0).unwrap();
        b.rate("src", 2).unwrap().rate("dst", 3).unwrap();
        b.coupling(c);
        let rec = b.observe(Recorder::new().record("dst.u", "u"));
        let mut sys = b.build(1.0, 0.0).unwrap();
        sys.run_steps(12).unwrap();
        sys.observer(rec).unwrap().series("u").unwrap().to_vec()
    };
    // src.x is published at k = 2, 4, 6, ... with value k.
    // GS: dst samples at k = 0, 3, 6, 9, 12 the latest published value: 0, 2, 6, 8, 12.
    let gs = run(Coupling::GaussSeidel);
    assert_eq!(gs, [0., 0., 0., 2., 2., 2., 6., 6., 6., 8., 8., 8., 12.]);
    // Jacobi (libcosim): transfer only at multiples of lcm(2, 3) = 6.
    let jac = run(Coupling::Jacobi);
    assert_eq!(jac, [0., 0., 0., 0., 0., 0., 6., 6., 6., 6., 6., 6., 12.]);
}
