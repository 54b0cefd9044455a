//! `Inertia`: a rigid rotating body with viscous friction to ground.
//!
//! # Equations (SI units)
//! ```text
//!   J ω̇ = τ − b ω,      φ̇ = ω,      τ = tau1 + tau2 + tau3
//! ```
//! - `J` (kg.m2, > 0): moment of inertia; `b` (N.m.s/rad, ≥ 0): viscous friction to ground;
//! - `phi0` (rad), `w0` (rad/s): initial angle and speed at `t0`;
//! - inputs `tau1`, `tau2`, `tau3` (N.m, start 0): torques on the body, summed, each positive when it
//!   accelerates the body in the positive direction (three inputs so that drive, shaft and friction
//!   can act on one body without a summing block);
//! - outputs `phi` (rad), `w` (rad/s): the state, no direct feedthrough;
//!   `a` (rad/s2) = (τ − b ω)/J, the acceleration at the current instant: direct feedthrough on the
//!   three torque inputs.
//!
//! # Integration: exact for the held torque
//! Over a step `[t, t+h]` the input torque τ is held (zero-order hold, FMI co-simulation), and the
//! linear ODE is solved exactly. With `f = (τ − b ω(t))/J` (acceleration at `t`) and `x = b h / J`:
//! ```text
//!   ω(t+h) = ω(t) + f h E1(x),          E1(x) = (1 − e^(−x))/x          (E1(0) = 1)
//!   φ(t+h) = φ(t) + ω(t) h + f h² E2(x), E2(x) = (x − 1 + e^(−x))/x²     (E2(0) = 1/2)
//! ```
//! For `b = 0` this is the polynomial solution `ω + τh/J`, `φ + ωh + τh²/(2J)`; for `b > 0` it is the
//! exponential approach of ω to `τ/b` with time constant `J/b`. `E1` uses `expm1`, `E2` a Taylor
//! series below `x = 0.1` (no cancellation), so the two cases join continuously as `b → 0`.
//! Hence one body under a piecewise-constant torque is exact to rounding for any `h`: the block
//! itself imposes no step-size limit, also not for very large `b h / J`.
//!
//! # Accuracy of a composed chain (co-simulation coupling)
//! In a chain (Inertia–Shaft–Inertia, Inertia–Backlash–Inertia, Inertia–Friction) the coupling torque
//! is computed at the communication point `t` from the states at `t` and *held* over the step. For a
//! coupling torque that varies along the trajectory this is an explicit, first-order method:
//! per step the angle error is O(h³) but the speed error is `½ h² τ̇/J` = O(h²), so the global error
//! over a fixed horizon is **O(h), first order** (not the exactness of the single body). For a
//! linear spring `Ks` between `Ja` and `Jb` the relative mode `δ = φa − φb`, of frequency
//! `ω = √(Ks (1/Ja + 1/Jb))`, is advanced per step by
//! ```text
//!   [δ, δ̇]⁺ = [[1 − (ωh)²/2, h], [−ω² h, 1]] [δ, δ̇],     det = 1 + (ωh)²/2
//! ```
//! so its (modified) energy grows by the factor `1 + (ωh)²/2` per step: an undamped coupling has a
//! numerical *negative* damping ratio `ζ_num ≈ −ωh/4`, the energy error over a horizon `T` is
//! `≈ ω² h T / 2`, first order in `h` (test `energy_error_of_hand_coupled_two_mass_is_first_order`).
//! With a spring–damper (damping `b_s`, `2ζω = b_s (1/Ja + 1/Jb)`) the relative mode is stable iff
//! `ωh < 4ζ` and `ζωh < 1` (Jury conditions of the step matrix; the most generous case is `ζ = ½`,
//! `ωh < 2`). The rigid-body mode is exact and the total momentum `Ja ωa + Jb ωb` is conserved to
//! rounding, because both bodies receive opposite torques over the same step.
//!
//! State: `[φ, ω]`.

use std::sync::LazyLock;
use torsion_core::{restore_into, Block, BlockError, BlockSpec, VarSpec};
use torsion_kernels::{inertia as kernel, StdMath};

/// Rigid body `J ω̇ = Σ τ − b ω`, integrated exactly for held torques (kernel
/// [`torsion_kernels::inertia`]).
#[derive(Debug, Clone, Default)]
pub struct Inertia {
    p: kernel::Params,
    /// `[φ, ω]`
    s: kernel::State,
}

impl Inertia {
    /// Parameter `J`: moment of inertia (kg·m², > 0).
    pub const J: usize = 0;
    /// Parameter `b`: viscous friction to ground (N·m·s/rad, ≥ 0).
    pub const B: usize = 1;
    /// Parameter `phi0`: angle at `t0` (rad).
    pub const PHI0: usize = 2;
    /// Parameter `w0`: speed at `t0` (rad/s).
    pub const W0: usize = 3;
    /// Input `tau1`: torque on the body, e.g. the drive (N·m, positive accelerates it).
    pub const TAU1: usize = 4;
    /// Input `tau2`: torque on the body, e.g. a shaft (N·m, positive accelerates it).
    pub const TAU2: usize = 5;
    /// Input `tau3`: torque on the body, e.g. friction (N·m, positive accelerates it).
    pub const TAU3: usize = 6;
    /// Output `phi`: angle φ (rad).
    pub const PHI: usize = 7;
    /// Output `w`: speed ω (rad/s).
    pub const W: usize = 8;
    /// Output `a`: acceleration `(tau1 + tau2 + tau3 − b ω)/J` at the current instant (rad/s²).
    pub const A: usize = 9;

    /// A body whose parameters come from the value vector at `configure`.
    pub fn new() -> Self {
        Self::default()
    }
}

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Inertia",
        "rigid body J dw/dt = tau1 + tau2 + tau3 - b w, exact for held torques",
        vec![
            VarSpec::param("J", "kg.m2", 1.0).positive().describe("moment of inertia"),
            VarSpec::param("b", "N.m.s/rad", 0.0).non_negative().describe("viscous friction to ground"),
            VarSpec::param("phi0", "rad", 0.0).describe("initial angle"),
            VarSpec::param("w0", "rad/s", 0.0).describe("initial speed"),
            VarSpec::input("tau1", "N.m", 0.0).describe("torque on the body (e.g. drive)"),
            VarSpec::input("tau2", "N.m", 0.0).describe("torque on the body (e.g. shaft)"),
            VarSpec::input("tau3", "N.m", 0.0).describe("torque on the body (e.g. friction)"),
            VarSpec::output("phi", "rad").describe("angle"),
            VarSpec::output("w", "rad/s").describe("speed"),
            VarSpec::output("a", "rad/s2")
                .feedthrough(&[Inertia::TAU1, Inertia::TAU2, Inertia::TAU3])
                .describe("acceleration (tau1 + tau2 + tau3 - b w)/J at the current instant"),
        ],
    )
});

impl Inertia {
    fn torque(v: &[f64]) -> f64 {
        v[Self::TAU1] + v[Self::TAU2] + v[Self::TAU3]
    }
    fn write_state(&self, v: &mut [f64]) {
        v[Self::PHI] = self.s.x[0];
        v[Self::W] = self.s.x[1];
    }
}

impl Block for Inertia {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.p = kernel::Params { j: v[Self::J], b: v[Self::B] };
        let x = self.p.b / self.p.j;
        if !x.is_finite() {
            return Err(BlockError::inconsistent(format!(
                "b/J = {} / {} = {x} is not finite; J must not be that small relative to b",
                self.p.b, self.p.j
            )));
        }
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.s = kernel::State { x: [v[Self::PHI0], v[Self::W0]] };
        self.write_state(v);
        self.evaluate(t0, v)?;
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[Self::A] = kernel::acceleration(&self.p, &self.s, Self::torque(v));
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let tau = Self::torque(v);
        if !tau.is_finite() {
            return Err(BlockError::NonFinite { var: "tau1 + tau2 + tau3".into(), value: tau });
        }
        let next = kernel::next::<StdMath>(&self.p, &self.s, tau, h);
        if let Some(i) = next.x.iter().position(|x| !x.is_finite()) {
            let var = ["phi", "w"][i];
            return Err(BlockError::NonFinite { var: var.into(), value: next.x[i] });
        }
        self.s = next;
        self.write_state(v);
        Ok(())
    }
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        out.extend_from_slice(&self.s.x);
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        restore_into(&mut self.s.x, s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mech::shaft::Shaft;
    use torsion_core::Instance;

    fn body(j: f64, b: f64, phi0: f64, w0: f64) -> Instance {
        let mut i = Instance::new("body", Box::new(Inertia::new()));
        for (n, x) in [("J", j), ("b", b), ("phi0", phi0), ("w0", w0)] {
            i.set(n, x).unwrap();
        }
        i
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * (1.0 + a.abs().max(b.abs()))
    }

    #[test]
    fn spec_is_valid_and_only_acceleration_has_feedthrough() {
        assert_eq!(SPEC.validate(), Ok(()));
        let names = ["J", "b", "phi0", "w0", "tau1", "tau2", "tau3", "phi", "w", "a"];
        for (i, n) in names.iter().enumerate() {
            assert_eq!(SPEC.vr(n), Some(i as u32), "{n}");
        }
        assert!(SPEC.vars[Inertia::PHI].depends_on.is_empty());
        assert!(SPEC.vars[Inertia::W].depends_on.is_empty());
        assert_eq!(SPEC.vars[Inertia::A].depends_on, vec![4, 5, 6]);
    }

    #[test]
    fn constant_torque_gives_the_exact_parabola_for_any_step() {
        // φ = φ0 + ω0 t + τ t²/(2J), ω = ω0 + τ t/J, exact (b = 0).
        let (j, phi0, w0) = (0.25, 0.3, -2.0);
        let (t1, t2, t3) = (0.4, 1.1, -0.25); // summed: 1.25 N.m
        let tau = t1 + t2 + t3;
        for (h, n) in [(1e-3, 3000), (0.1, 30), (3.0, 1)] {
            let mut i = body(j, 0.0, phi0, w0);
            for (name, x) in [("tau1", t1), ("tau2", t2), ("tau3", t3)] {
                i.set(name, x).unwrap();
            }
            i.initialize(0.0).unwrap();
            assert_eq!(i.get("a").unwrap(), tau / j);
            for k in 1..=n {
                i.step(h).unwrap();
                let t = k as f64 * h;
                let phi = phi0 + w0 * t + tau * t * t / (2.0 * j);
                let w = w0 + tau * t / j;
                assert!(close(i.get("phi").unwrap(), phi, 1e-13), "h {h} k {k}: {} vs {phi}", i.get("phi").unwrap());
                assert!(close(i.get("w").unwrap(), w, 1e-13), "h {h} k {k}");
            }
        }
    }

    #[test]
    fn acceleration_output_follows_the_inputs_before_the_step() {
        let mut i = body(0.5, 0.2, 0.0, 1.0);
        i.initialize(0.0).unwrap();
        assert_eq!(i.get("a").unwrap(), -0.4, "(0 − 0.2·1)/0.5");
        i.set("tau1", 1.0).unwrap();
        i.set("tau3", -0.3).unwrap();
        assert_eq!(i.get("a").unwrap(), (0.7 - 0.2) / 0.5, "direct feedthrough, same instant");
        assert_eq!((i.get("phi").unwrap(), i.get("w").unwrap()), (0.0, 1.0), "state unchanged by evaluate");
    }

    #[test]
    fn viscous_body_approaches_tau_over_b_exponentially() {
        // ω(t) = τ/b + (ω0 − τ/b) e^(−bt/J),  φ(t) = φ0 + (τ/b) t + (ω0 − τ/b)(J/b)(1 − e^(−bt/J)).
        let (j, b, phi0, w0, tau) = (2.0, 0.5, 1.0, 3.0, 4.0);
        let winf = tau / b;
        for h in [1e-2, 0.37, 5.0] {
            let mut i = body(j, b, phi0, w0);
            i.set("tau2", tau).unwrap();
            i.initialize(0.0).unwrap();
            for k in 1..=(20.0 / h) as usize {
                i.step(h).unwrap();
                let t = k as f64 * h;
                let e = (-b * t / j).exp();
                let w = winf + (w0 - winf) * e;
                let phi = phi0 + winf * t + (w0 - winf) * (j / b) * (1.0 - e);
                assert!(close(i.get("w").unwrap(), w, 1e-12), "h {h} t {t}");
                assert!(close(i.get("phi").unwrap(), phi, 1e-12), "h {h} t {t}");
                assert!(close(i.get("a").unwrap(), (tau - b * w) / j, 1e-12));
            }
        }
        // very stiff damping (b h / J = 1e6) stays exact: ω jumps to τ/b, no instability
        let mut i = body(1e-3, 1e3, 0.0, 10.0);
        i.set("tau1", 2.0).unwrap();
        i.initialize(0.0).unwrap();
        i.step(1.0).unwrap();
        assert!(close(i.get("w").unwrap(), 2e-3, 1e-12));
        assert!(close(i.get("phi").unwrap(), 2e-3 * 1.0 + (10.0 - 2e-3) * 1e-6, 1e-12));
    }

    #[test]
    fn small_damping_joins_the_undamped_solution_continuously() {
        // The series branch (x < 0.1) and the expm1 branch agree with the closed forms.
        for x in [1e-300f64, 1e-12, 1e-6, 1e-3, 0.0999, 0.1, 0.1001, 0.5, 3.0, 40.0, 1e8] {
            let (e1, e2) = kernel::phi_functions::<StdMath>(x);
            let e1_ref = if x > 1e-3 {
                (1.0 - (-x).exp()) / x
            } else {
                1.0 - x / 2.0 + x * x / 6.0 - x.powi(3) / 24.0 + x.powi(4) / 120.0
            };
            let e2_ref = if x > 0.02 {
                (x - 1.0 + (-x).exp()) / (x * x)
            } else {
                0.5 - x / 6.0 + x * x / 24.0 - x.powi(3) / 120.0 + x.powi(4) / 720.0 - x.powi(5) / 5040.0
            };
            assert!(close(e1, e1_ref, 1e-12) && close(e2, e2_ref, 1e-12), "x {x}: {e1} {e2}");
        }
        assert_eq!(kernel::phi_functions::<StdMath>(0.0), (1.0, 0.5));
        let run = |b: f64| {
            let mut i = body(1.0, b, 0.0, 1.0);
            i.set("tau1", 1.0).unwrap();
            i.initialize(0.0).unwrap();
            i.step(1.0).unwrap();
            (i.get("phi").unwrap(), i.get("w").unwrap())
        };
        let (p0, w0) = run(0.0);
        assert_eq!((p0, w0), (1.5, 2.0));
        let (p, w) = run(1e-9);
        assert!((p - p0).abs() < 2e-9 && (w - w0).abs() < 2e-9);
    }

    #[test]
    fn parameters_are_checked_and_state_restores() {
        let mut i = Instance::new("m", Box::new(Inertia::new()));
        assert!(i.set("J", 0.0).is_err());
        assert!(i.set("b", -1.0).is_err());
        assert!(i.set("w0", f64::NAN).is_err());
        i.set("J", 1e-300).unwrap();
        i.set("b", 1e300).unwrap();
        let e = i.initialize(0.0).unwrap_err().to_string();
        assert!(e.contains("b/J"), "{e}");
        let mut i = body(1.0, 0.0, 0.0, 1.0);
        i.initialize(0.0).unwrap();
        i.step(0.5).unwrap();
        let snap = i.snapshot().unwrap();
        assert_eq!(snap.internal, vec![0.5, 1.0]);
        let mut blk = Inertia::new();
        assert!(blk.set_state(&[1.0]).is_err());
    }

    /// Hand-coupled undamped Ja–Ks–Jb: returns (max relative energy error over [0, T], momentum drift).
    fn two_mass_energy_error(h: f64, t_end: f64, b_s: f64) -> (f64, f64, f64) {
        let (ja, jb, ks) = (1.0, 2.0, 100.0);
        let mut a = body(ja, 0.0, 0.1, 0.0);
        let mut bb = body(jb, 0.0, -0.05, 0.3);
        let mut s = Instance::new("shaft", Box::new(Shaft::new()));
        s.set("Ks", ks).unwrap();
        s.set("b", b_s).unwrap();
        for i in [&mut a, &mut bb, &mut s] {
            i.initialize(0.0).unwrap();
        }
        let energy = |a: &mut Instance, b: &mut Instance| {
            let (pa, wa, pb, wb) =
                (a.get("phi").unwrap(), a.get("w").unwrap(), b.get("phi").unwrap(), b.get("w").unwrap());
            0.5 * ja * wa * wa + 0.5 * jb * wb * wb + 0.5 * ks * (pa - pb).powi(2)
        };
        let momentum = |a: &mut Instance, b: &mut Instance| ja * a.get("w").unwrap() + jb * b.get("w").unwrap();
        let (e0, m0) = (energy(&mut a, &mut bb), momentum(&mut a, &mut bb));
        let (mut err, mut mdrift) = (0.0f64, 0.0f64);
        let n = (t_end / h).round() as usize;
        for _ in 0..n {
            // communication point: outputs → inputs, feedthrough in order (shaft), then step all
            for (src, dst) in [("phi", "phi_a"), ("w", "w_a")] {
                s.set(dst, a.get(src).unwrap()).unwrap();
            }
            for (src, dst) in [("phi", "phi_b"), ("w", "w_b")] {
                s.set(dst, bb.get(src).unwrap()).unwrap();
            }
            a.set("tau2", s.get("tau_a").unwrap()).unwrap();
            bb.set("tau2", s.get("tau_b").unwrap()).unwrap();
            for i in [&mut a, &mut bb, &mut s] {
                i.step(h).unwrap();
            }
            err = err.max((energy(&mut a, &mut bb) - e0).abs() / e0);
            mdrift = mdrift.max((momentum(&mut a, &mut bb) - m0).abs());
        }
        (err, mdrift, energy(&mut a, &mut bb) / e0)
    }

    #[test]
    fn energy_error_of_hand_coupled_two_mass_is_first_order() {
        // ω_r = √(Ks (1/Ja + 1/Jb)) = √150; predicted energy error ≈ ω² h T / 2 (module doc).
        let (t_end, h0) = (1.0, 1e-3);
        let errs: Vec<f64> = [h0, h0 / 2.0, h0 / 4.0].iter().map(|&h| two_mass_energy_error(h, t_end, 0.0).0).collect();
        let p1 = (errs[0] / errs[1]).log2();
        let p2 = (errs[1] / errs[2]).log2();
        assert!((0.9..1.1).contains(&p1) && (0.9..1.1).contains(&p2), "observed orders {p1} {p2} from {errs:?}");
        let w2 = 150.0;
        for (k, e) in errs.iter().enumerate() {
            let predicted = w2 * (h0 / 2f64.powi(k as i32)) * t_end / 2.0;
            assert!((e / predicted - 1.0).abs() < 0.1, "error {e} vs predicted {predicted}");
        }
        let (_, mdrift, _) = two_mass_energy_error(h0, t_end, 0.0);
        assert!(mdrift < 1e-13, "momentum is conserved by opposite held torques: drift {mdrift}");
    }

    #[test]
    fn damped_coupling_is_stable_iff_wh_below_4_zeta() {
        // Relative mode: ω = √150, 2ζω = b_s (1/Ja + 1/Jb) = 1.5 b_s. With ζ = 0.01, the boundary is
        // h* = 4ζ/ω. Below it the energy decays, above it it grows (module doc, Jury conditions).
        let w = 150f64.sqrt();
        let zeta = 0.01;
        let b_s = 2.0 * zeta * w / 1.5;
        let h_star = 4.0 * zeta / w;
        let (_, _, below) = two_mass_energy_error(0.7 * h_star, 20.0, b_s);
        let (_, _, above) = two_mass_energy_error(1.3 * h_star, 20.0, b_s);
        // The rigid-mode kinetic energy (momentum 0.6) stays; only the oscillating part changes,
        // by the factor |λ|^(2N) = (1 − 2ζωh + (ωh)²/2)^N over N steps.
        let (ja, jb) = (1.0, 2.0);
        let rigid = 0.5 * 0.6f64.powi(2) / (ja + jb);
        let e0 = 0.5 * jb * 0.09 + 0.5 * 100.0 * 0.15f64.powi(2);
        for (factor, e_end) in [(0.7, below), (1.3, above)] {
            let h = factor * h_star;
            let n = (20.0 / h).round();
            let predicted = (1.0 - 2.0 * zeta * w * h + (w * h).powi(2) / 2.0).powf(n);
            let osc = (e_end * e0 - rigid) / (e0 - rigid);
            assert!(
                (osc / predicted - 1.0).abs() < 0.1,
                "h = {factor} h*: oscillating energy x{osc}, predicted {predicted}"
            );
            assert!(if factor < 1.0 { osc < 0.5 } else { osc > 2.0 }, "decays below the limit, grows above: {osc}");
        }
    }
}
