//! Identification on records of torsion's own bench (issue 20, item 2): a `TwoMass` plant and an
//! 8000-count `Encoder` at 1 kHz, 20 s of PRBS on the torque, open loop and closed loop, for three
//! plants that are not the papers' benches. Targets against the true parameters: `Jm`, `Jl`, `Ks`
//! within 3 %, resonance and antiresonance within 1 %.

mod support;

use support::{bench_record, slow_pi, Loop};
use torsion_blocks::registry::{instantiate, Args};
use torsion_identify::{identify, Estimator, IdentifyError, Options, Params};

/// Three plants: ratio r from 1.2 to 2, antiresonance from 16 to 62 Hz, ξ_z from 0.008 to 0.03.
fn plants() -> [(&'static str, Params); 3] {
    [
        ("A", Params { jm: 0.01, jl: 0.03, ks: 300.0, b: 0.05, bm: 0.002, bl: 0.001 }),
        ("B", Params { jm: 0.004, jl: 0.006, ks: 150.0, b: 0.02, bm: 0.001, bl: 0.002 }),
        ("C", Params { jm: 0.05, jl: 0.02, ks: 3000.0, b: 0.5, bm: 0.005, bl: 0.0 }),
    ]
}

fn check(name: &str, truth: &Params, lp: Loop, amplitude: f64) {
    let rec = bench_record(truth, lp, amplitude, 0x1d2c3, 20.0);
    let id = identify(&rec, &Options::default()).unwrap_or_else(|e| panic!("plant {name}: {e}"));
    let p = &id.plant;
    let tm = truth.two_mass().unwrap();
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    let errs = [
        ("Jm", rel(p.params.jm, truth.jm), 0.03),
        ("Jl", rel(p.params.jl, truth.jl), 0.03),
        ("Ks", rel(p.params.ks, truth.ks), 0.03),
        ("wr", rel(p.wr, tm.wr()), 0.01),
        ("wa", rel(p.wa, tm.wa()), 0.01),
    ];
    eprintln!(
        "plant {name} {:?}: {} | xi_z {} vs {} | residual {:.4} coherence {:.3} iterations {}",
        p.fit.estimator,
        errs.iter().map(|(n, e, _)| format!("{n} {:.3}%", 100.0 * e)).collect::<Vec<_>>().join(", "),
        p.xi_z,
        tm.xi_z(),
        p.fit.residual,
        p.fit.coherence,
        p.fit.iterations
    );
    for (what, e, tol) in errs {
        assert!(e < tol, "plant {name}: {what} off by {:.3} % (allowed {} %)", 100.0 * e, 100.0 * tol);
    }
    let want = if matches!(lp, Loop::Open) { Estimator::H1 } else { Estimator::ClosedLoop };
    assert_eq!(p.fit.estimator, want);
    // the bound covers the sampling lag the continuous nominal plant leaves out: |e^{-iωTs} − 1| ≈ ωTs
    for (w, d) in p.uncertainty.w.iter().zip(&p.uncertainty.delta) {
        if *w > p.fit.band[0] && *w < p.fit.band[1] {
            assert!(*d >= 0.8 * (w * support::TS).min(1.0), "plant {name}: |δ({w})| = {d} below the sampling lag");
        }
    }
}

#[test]
fn the_sampled_model_is_the_benchs_response_from_torque_command_to_encoder_speed() {
    // An impulse u_0 = 1000 N·m on the bench (friction large enough that the rigid-body mode
    // decays within the record, an encoder of 1e9 counts: a speed resolution of 6e-6 rad/s); the
    // DFT of the recorded speed over u_0 is G(e^{iωTs}) of the fit's model, timing included.
    // (The match is 1e-8 at 20 rad/s and 6e-6 at 2500 rad/s, where |G| is small against the resolution.)
    let p = Params { jm: 0.01, jl: 0.03, ks: 300.0, b: 0.05, bm: 0.4, bl: 0.4 };
    let n = 16_384;
    let impulse = support::Excitation::Table(vec![(0.0, 1000.0), (0.5 * support::TS, 0.0)]);
    let rec = support::simulate(&p, Loop::Open, &impulse, 1e9, n);
    assert_eq!(rec.u[0], 1000.0);
    assert!(rec.y[0] == 0.0 && rec.y[1] > 0.0, "the speed responds one sample after the torque");
    let model = torsion_identify::SampledModel::new(&p, support::TS).unwrap();
    for w in [20.0, 99.0, 200.0, 700.0, 2500.0] {
        let dft: torsion_identify::Complex<f64> = rec
            .y
            .iter()
            .enumerate()
            .map(|(k, y)| y * torsion_identify::Complex::from_polar(1.0, -w * support::TS * k as f64))
            .sum::<torsion_identify::Complex<f64>>()
            / 1000.0;
        let g = model.response(w);
        assert!((dft / g - 1.0).norm() < 1e-4, "ω = {w}: bench {dft}, model {g}");
    }
}

#[test]
fn open_loop_prbs_identifies_three_plants_within_target() {
    for (name, p) in plants() {
        check(name, &p, Loop::Open, 100.0 * (p.jm + p.jl));
    }
}

#[test]
fn closed_loop_pi_and_ip_with_prbs_at_the_torque_identify_three_plants_within_target() {
    for (i, (name, p)) in plants().into_iter().enumerate() {
        let (kp, ki) = slow_pi(&p);
        // reference 0: PI (wp = 1) and IP (wp = 0) are the same loop; both kinds are exercised
        let wp = if i % 2 == 0 { 1.0 } else { 0.0 };
        check(name, &p, Loop::Closed { kp, ki, wp }, 100.0 * (p.jm + p.jl));
    }
}

#[test]
fn records_without_usable_excitation_are_one_clear_error_each() {
    let (_, truth) = plants()[0];
    let rec = bench_record(&truth, Loop::Open, 100.0 * (truth.jm + truth.jl), 7, 20.0);
    let n = rec.len();
    let t: Vec<f64> = (0..n).map(|k| k as f64 * support::TS).collect();
    // no input at all
    let zero = torsion_identify::Record::new(&t, vec![0.0; n], rec.y.clone(), None).unwrap();
    let e = identify(&zero, &Options::default()).unwrap_err();
    assert!(matches!(e, IdentifyError::NoExcitation { .. }), "{e}");
    // an output that does not come from the input: a PRBS of another register length
    let other = support::prbs(15, 1.0, 12345, n);
    let unrelated = torsion_identify::Record::new(&t, rec.u.clone(), other, None).unwrap();
    let e = identify(&unrelated, &Options::default()).unwrap_err();
    assert!(matches!(e, IdentifyError::NoExcitation { .. }), "{e}");
    assert!(e.to_string().contains("mean coherence"), "{e}");
    // a band below what 2048-sample segments resolve (Δω = 3.07 rad/s)
    let e = identify(&rec, &Options { band: Some((2.0, 600.0)), ..Options::default() }).unwrap_err();
    assert!(matches!(e, IdentifyError::TooShort { .. }), "{e}");
    assert!(e.to_string().contains("band starts at 2 rad/s"), "{e}");
    // a plant without resonance: a first-order lag y = u/(J s + d), sampled exactly
    let (a, g) = ((-support::TS * 5.0f64).exp(), (1.0 - (-support::TS * 5.0f64).exp()) / 5.0 / 0.04);
    let mut y = vec![0.0; n];
    for k in 1..n {
        y[k] = a * y[k - 1] + g * rec.u[k - 1];
    }
    let lag = torsion_identify::Record::new(&t, rec.u.clone(), y, None).unwrap();
    let e = identify(&lag, &Options::default()).unwrap_err();
    assert!(matches!(e, IdentifyError::NoResonance { .. }), "{e}");
}

#[test]
fn records_the_two_mass_model_cannot_fit_are_an_error_not_a_wrong_plant() {
    // Three records with no two-mass motor-side response in them, each over the default band and
    // over bands where the measurement is coherent: every one is an error, never a plant.
    let (_, a) = plants()[0];
    let amplitude = 100.0 * (a.jm + a.jl);
    let steps = 20_000;
    let bands = [None, Some((10.0, 100.0)), Some((10.0, 300.0)), Some((30.0, 600.0)), Some((50.0, 400.0))];
    let fails = |name: &str, rec: &torsion_identify::Record| -> Vec<IdentifyError> {
        bands
            .iter()
            .map(|&band| match identify(rec, &Options { band, ..Options::default() }) {
                Ok(id) => panic!("{name}, band {band:?}: a plant {:?} from a record that has none", id.plant.params),
                Err(e) => e,
            })
            .collect()
    };
    // a rigid body (one Inertia of the plant's total inertia, with friction): over 30–600 rad/s it
    // fits as Jl → 0 with its pole and zero 0.6 rad/s apart, less than a bin — refused as unresolved
    let one_mass = support::open_record(
        |b| {
            b.add(instantiate("j", "Inertia", &Args::new(), &[("J", a.jm + a.jl), ("b", 0.01)]).unwrap()).unwrap();
        },
        "j.tau1",
        "j.phi",
        amplitude,
        7,
        steps,
    );
    let e = fails("one mass", &one_mass);
    assert!(matches!(e[0], IdentifyError::NoExcitation { .. }), "{}", e[0]);
    assert!(
        matches!(&e[3], IdentifyError::NoResonance { why, .. } if why.contains("no resolved two-mass mode")),
        "{}",
        e[3]
    );
    // the wrong sensor: the encoder on the load side of plant A (a resonance, no antiresonance)
    let load_side = support::open_record(
        |b| {
            let p = [("Jm", a.jm), ("Jl", a.jl), ("Ks", a.ks), ("b", a.b), ("bm", a.bm), ("bl", a.bl)];
            b.add(instantiate("p", "TwoMass", &Args::new(), &p).unwrap()).unwrap();
        },
        "p.tau_m",
        "p.phi_l",
        amplitude,
        7,
        steps,
    );
    let e = fails("load side", &load_side);
    assert!(e.iter().any(|e| matches!(e, IdentifyError::NoConvergence { .. })), "{e:?}");
    assert!(
        matches!(&e[4], IdentifyError::NoResonance { why, .. } if why.contains("no antiresonance dip")),
        "{}",
        e[4]
    );
    // pure noise: a "speed" that is Gaussian noise (the Noise block), nothing of the torque in it
    let rec = bench_record(&a, Loop::Open, amplitude, 7, 20.0);
    let t: Vec<f64> = (0..rec.len()).map(|k| k as f64 * support::TS).collect();
    let noise = torsion_identify::Record::new(&t, rec.u.clone(), support::noise(1.0, 99, rec.len()), None).unwrap();
    for e in fails("noise", &noise) {
        assert!(matches!(e, IdentifyError::NoExcitation { .. }), "{e}");
    }
}
