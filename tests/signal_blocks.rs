//! The excitation blocks in a system (docs/blocks/signal.md): a system description (JSON, with
//! `Sum`'s structural argument `signs`) adds a `Prbs`, a `Noise` and a constant bias, scales the sum
//! with a `Gain` and drives a frictionless `TwoMass`, at a base step ten times finer than the
//! sources' `Ts`. Checked by the master's recorded rows:
//!
//! - the sampled sources change only at their sample instants and hold in between (zero-order
//!   hold of the multi-rate master); the `Noise` values are the kernel's `z_k` of the seed, and the
//!   `Prbs` repeats after `(2^n − 1)·bit_samples` samples;
//! - `Sum` and `Gain` give exactly `k·((prbs + noise) − bias)` at every row;
//! - physics: without friction the plant's angular momentum `Jm ω_m + Jl ω_l` is the integral of
//!   the held torque, `h Σ τ_i` (the TwoMass discretization is exact for a held input), to 1e-12.

use torsion_blocks::signal::noise::NoiseParams;
use torsion_master::SystemDesc;

const JM: f64 = 2.0e-3;
const JL: f64 = 5.0e-3;

fn description() -> String {
    format!(
        r#"{{
  "format": "torsion-system",
  "version": 1,
  "base_step": 0.0001,
  "instances": [
    {{ "name": "prbs", "kind": "Prbs",
       "params": {{ "n": 6, "bit_samples": 2, "Ts": 0.001, "amplitude": 0.3, "seed": 5 }} }},
    {{ "name": "noise", "kind": "Noise", "params": {{ "Ts": 0.001, "sd": 0.05, "seed": 3 }} }},
    {{ "name": "bias", "kind": "Constant", "params": {{ "value": 0.01 }} }},
    {{ "name": "sum", "kind": "Sum", "args": {{ "signs": "++-" }} }},
    {{ "name": "gain", "kind": "Gain", "params": {{ "k": 2.0 }} }},
    {{ "name": "plant", "kind": "TwoMass", "params": {{ "Jm": {JM}, "Jl": {JL}, "Ks": 1.5, "b": 0.0 }} }}
  ],
  "connections": [
    {{ "from": "prbs.y", "to": "sum.u1" }},
    {{ "from": "noise.y", "to": "sum.u2" }},
    {{ "from": "bias.y", "to": "sum.u3" }},
    {{ "from": "sum.y", "to": "gain.u" }},
    {{ "from": "gain.y", "to": "plant.tau_m" }}
  ],
  "recording": {{ "vars": [
    {{ "path": "prbs.y", "alias": "prbs" }},
    {{ "path": "noise.y", "alias": "noise" }},
    {{ "path": "gain.y", "alias": "tau" }},
    {{ "path": "plant.w_m", "alias": "w_m" }},
    {{ "path": "plant.w_l", "alias": "w_l" }}
  ] }}
}}"#
    )
}

#[test]
fn prbs_and_noise_summed_into_a_plant_hold_per_sample_and_conserve_momentum() {
    let desc = SystemDesc::from_json(&description(), "signal_blocks.json").unwrap();
    let sim = desc.simulate(0.4, |_| {}).unwrap();
    assert!(sim.warnings.is_empty(), "{:?}", sim.warnings);
    let r = &sim.recorder;
    let col = |a: &str| r.series(a).unwrap().to_vec();
    let (prbs, noise, tau, w_m, w_l) = (col("prbs"), col("noise"), col("tau"), col("w_m"), col("w_l"));
    let rows = r.time().len();
    assert_eq!(rows, 4001, "0.4 s of 0.1 ms, both ends");
    let ratio = 10; // Ts / base step

    // hold: constant within each sample period, the noise new at every sample
    let sample = |k: usize| k / ratio;
    for k in 1..rows {
        if sample(k) == sample(k - 1) {
            assert_eq!((prbs[k], noise[k]), (prbs[k - 1], noise[k - 1]), "row {k}: held within the sample");
        } else {
            assert_ne!(noise[k], noise[k - 1], "row {k}: a new noise sample");
        }
    }
    let p = NoiseParams::new(3, 0.0, 0.05);
    for k in (0..rows).step_by(ratio) {
        assert_eq!(noise[k], p.output(sample(k) as u64), "row {k}: z_k of seed 3");
    }
    // the PRBS: ±0.3, period (2^6 − 1)·2 = 126 samples, not 63
    let bits: Vec<f64> = (0..rows).step_by(ratio).map(|k| prbs[k]).collect();
    assert!(bits.iter().all(|&y| y == 0.3 || y == -0.3));
    assert!((0..bits.len() - 126).all(|j| bits[j] == bits[j + 126]), "period 126 samples");
    assert!((0..bits.len() - 63).any(|j| bits[j] != bits[j + 63]), "not 63");

    // Sum "++-" and Gain 2, exactly
    for k in 0..rows {
        assert_eq!(tau[k], 2.0 * ((prbs[k] + noise[k]) - 0.01), "row {k}");
    }

    // momentum: Jm w_m + Jl w_l = h Σ_{i<k} τ_i (rigid-body mode of the frictionless plant)
    let h = 1e-4;
    let (mut impulse, mut worst) = (0.0, 0.0f64);
    for k in 0..rows {
        let momentum = JM * w_m[k] + JL * w_l[k];
        worst = worst.max((momentum - impulse).abs());
        impulse += h * tau[k];
    }
    let scale = tau.iter().fold(0.0f64, |m, t| m.max(t.abs())) * 0.4;
    assert!(worst <= 1e-12 * scale, "momentum vs impulse: max |Δ| = {worst:e} (scale {scale:e})");
    // the excitation moves the plant (the check is not of a resting system)
    assert!(w_m.iter().any(|w| w.abs() > 0.1), "max |w_m| = {}", w_m.iter().fold(0.0f64, |m, w| m.max(w.abs())));
}
