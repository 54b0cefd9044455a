//! Linear two-mass plant (kind `TwoMass`): motor inertia and load inertia joined
//! by a compliant shaft with internal damping, viscous friction on both sides.
//!
//! # Equations (001 eqs. 1–2, with the friction of 001 eqs. 8–9)
//!
//! ```text
//! Jm ω̇m = τm − τs − bm ωm
//! Jl ω̇l = τs − bl ωl + τl
//! φ̇m = ωm,  φ̇l = ωl
//! τs = Ks (φm − φl) + b (ωm − ωl)        (shaft torque, spring + damper)
//! ```
//!
//! Transfer functions (zero initial state, 001 eq. 8–9):
//!
//! ```text
//! ωm/τm = (Jl s² + (b + bl) s + Ks) / (a3 s³ + a2 s² + a1 s + a0)
//! ωl/τm = (b s + Ks)                / (a3 s³ + a2 s² + a1 s + a0)
//! a3 = Jm Jl,  a2 = Jl (b + bm) + Jm (b + bl),
//! a1 = bm (bl + b) + Ks (Jm + Jl) + bl b,  a0 = Ks (bl + bm)
//! ```
//!
//! which reduce to 001 eq. 3 for `bm = bl = 0`. Undamped resonance and
//! antiresonance (001 eq. 4, 000 eqs. 2–3), written to the locals `w_r`, `w_a`:
//! `ω_r = √(Ks (1/Jm + 1/Jl))`, `ω_a = √(Ks/Jl)`. They ignore `b`, `bm`, `bl`.
//!
//! # Units and signs
//! SI: inertias `kg.m2`, `Ks` in `N.m/rad`, `b`, `bm`, `bl` in `N.m.s/rad`,
//! torques `N.m`, angles `rad`, speeds `rad/s`. All angles and speeds are positive
//! in one common direction of rotation. `tau_m` is positive when it accelerates
//! the motor, `tau_l` positive when it accelerates the load (001 eq. 1, `+T_l`):
//! a braking load torque is negative. `tau_s` is positive when the shaft is
//! twisted with the motor ahead (`φm > φl`); it decelerates the motor and
//! accelerates the load.
//!
//! # State and discretization
//! State `x = [φm, θ, ωm, ωl]` with the shaft twist `θ = φm − φl` (so that
//! `tau_s` keeps full precision when both angles grow large during long runs);
//! `phi_l = φm − θ`. All outputs are functions of the state (no direct
//! feedthrough); `initialize` writes them from the initial values.
//! `do_step(t, h)` applies the exact zero-order-hold discretization
//! `[[Ad, Bd], [0, I]] = exp([[A, B], [0, 0]] h)` (via
//! [`crate::lti::StateSpace::discretize`] with [`crate::lti::Method::Zoh`]): for
//! inputs held over the step the sampled result is the exact solution of the ODE
//! (error: round-off only, independent of `h`). The matrices are cached per step
//! size and recomputed only when `h` changes (module `plant::zoh`); the step itself
//! is a 4×4 matrix-vector product without allocation, and it and the outputs are the kernel
//! `torsion_kernels::two_mass`.
//!
//! # Variables
//! Parameters (fixed): `Jm`, `Jl` (> 0), `Ks` (> 0), `b`, `bm`, `bl` (≥ 0),
//! initial values `phi_m0`, `w_m0`, `phi_l0`, `w_l0`.
//! Inputs: `tau_m`, `tau_l` (default 0). Outputs: `w_m`, `w_l`, `phi_m`, `phi_l`,
//! `tau_s`. Locals: `w_r`, `w_a`.

use super::zoh::ZohCache;
use crate::lti::StateSpace;
use nalgebra::DMatrix;
use std::sync::LazyLock;
use torsion_core::{restore_into, Block, BlockError, BlockSpec, VarSpec};
use torsion_kernels::two_mass as kernel;

/// Linear two-mass plant with ZOH-exact discretization; the step and the outputs are those of the
/// kernel [`torsion_kernels::two_mass`].
#[derive(Debug, Clone)]
pub struct TwoMass {
    zoh: ZohCache,
    /// The kernel's parameters: ZOH matrices for the cached step, `Ks`, `b`.
    p: kernel::Params,
    /// `[φm, θ = φm − φl, ωm, ωl]`.
    s: kernel::State,
}

impl TwoMass {
    value_refs! {
        /// Parameter `Jm`: motor-side inertia (kg·m², > 0).
        JM = 0 => "Jm",
        /// Parameter `Jl`: load-side inertia (kg·m², > 0).
        JL = 1 => "Jl",
        /// Parameter `Ks`: shaft stiffness (N·m/rad, > 0).
        KS = 2 => "Ks",
        /// Parameter `b`: shaft internal damping (N·m·s/rad, ≥ 0).
        B = 3 => "b",
        /// Parameter `bm`: motor-side viscous friction to ground (N·m·s/rad, ≥ 0).
        BM = 4 => "bm",
        /// Parameter `bl`: load-side viscous friction to ground (N·m·s/rad, ≥ 0).
        BL = 5 => "bl",
        /// Parameter `phi_m0`: motor angle at `t0` (rad).
        PHI_M0 = 6 => "phi_m0",
        /// Parameter `w_m0`: motor speed at `t0` (rad/s).
        W_M0 = 7 => "w_m0",
        /// Parameter `phi_l0`: load angle at `t0` (rad).
        PHI_L0 = 8 => "phi_l0",
        /// Parameter `w_l0`: load speed at `t0` (rad/s).
        W_L0 = 9 => "w_l0",
        /// Input `tau_m`: motor torque τm (N·m, positive accelerates the motor).
        TAU_M = 10 => "tau_m",
        /// Input `tau_l`: load torque τl (N·m, positive accelerates the load; a braking load is negative).
        TAU_L = 11 => "tau_l",
        /// Output `w_m`: motor speed ωm (rad/s).
        W_M = 12 => "w_m",
        /// Output `w_l`: load speed ωl (rad/s).
        W_L = 13 => "w_l",
        /// Output `phi_m`: motor angle φm (rad).
        PHI_M = 14 => "phi_m",
        /// Output `phi_l`: load angle φl (rad).
        PHI_L = 15 => "phi_l",
        /// Output `tau_s`: shaft torque `τs = Ks (φm − φl) + b (ωm − ωl)` (N·m, positive with the motor ahead).
        TAU_S = 16 => "tau_s",
        /// Local `w_r`: undamped resonance `√(Ks (1/Jm + 1/Jl))` (rad/s).
        W_R = 17 => "w_r",
        /// Local `w_a`: undamped antiresonance `√(Ks/Jl)` (rad/s).
        W_A = 18 => "w_a",
    }

    /// A plant whose parameters come from the value vector at `configure`.
    pub fn new() -> Self {
        TwoMass { zoh: ZohCache::new(), p: kernel::Params::default(), s: kernel::State::default() }
    }

    /// The kernel parameters for the step `h` (after `configure`): the ZOH matrices the block
    /// steps with and the shaft coefficients of `τs` (what generated code runs with).
    pub fn kernel_params(&mut self, h: f64) -> Result<kernel::Params, BlockError> {
        self.zoh.ensure_fixed(h, &mut self.p.zoh)?;
        Ok(self.p)
    }

    /// The continuous model `ẋ = A x + B [τm, τl]` in the state `[φm, θ, ωm, ωl]`.
    pub fn state_space(jm: f64, jl: f64, ks: f64, b: f64, bm: f64, bl: f64) -> StateSpace {
        #[rustfmt::skip]
        let a = DMatrix::from_row_slice(4, 4, &[
            0.0, 0.0,      1.0,             0.0,
            0.0, 0.0,      1.0,             -1.0,
            0.0, -ks / jm, -(b + bm) / jm,  b / jm,
            0.0, ks / jl,  b / jl,          -(b + bl) / jl,
        ]);
        #[rustfmt::skip]
        let bb = DMatrix::from_row_slice(4, 2, &[
            0.0,      0.0,
            0.0,      0.0,
            1.0 / jm, 0.0,
            0.0,      1.0 / jl,
        ]);
        StateSpace { a, b: bb, c: DMatrix::identity(4, 4), d: DMatrix::zeros(4, 2) }
    }

    fn write_outputs(&self, v: &mut [f64]) {
        let o = kernel::output(&self.p, &self.s);
        v[Self::PHI_M] = o.phi_m;
        v[Self::PHI_L] = o.phi_l;
        v[Self::W_M] = o.w_m;
        v[Self::W_L] = o.w_l;
        v[Self::TAU_S] = o.tau_s;
    }
}

impl Default for TwoMass {
    fn default() -> Self {
        Self::new()
    }
}

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "TwoMass",
        "linear two-mass plant: motor and load inertia, compliant damped shaft, viscous friction (ZOH exact)",
        vec![
            VarSpec::param("Jm", "kg.m2", 2.18693e-3).positive().describe("motor-side inertia"),
            VarSpec::param("Jl", "kg.m2", 5.7613e-3).positive().describe("load-side inertia"),
            VarSpec::param("Ks", "N.m/rad", 0.6126).positive().describe("shaft stiffness"),
            VarSpec::param("b", "N.m.s/rad", 0.0).non_negative().describe("shaft internal damping"),
            VarSpec::param("bm", "N.m.s/rad", 0.0).non_negative().describe("motor-side viscous friction"),
            VarSpec::param("bl", "N.m.s/rad", 0.0).non_negative().describe("load-side viscous friction"),
            VarSpec::param("phi_m0", "rad", 0.0).describe("initial motor angle"),
            VarSpec::param("w_m0", "rad/s", 0.0).describe("initial motor speed"),
            VarSpec::param("phi_l0", "rad", 0.0).describe("initial load angle"),
            VarSpec::param("w_l0", "rad/s", 0.0).describe("initial load speed"),
            VarSpec::input("tau_m", "N.m", 0.0).describe("motor torque, positive accelerates the motor"),
            VarSpec::input("tau_l", "N.m", 0.0).describe("load torque, positive accelerates the load"),
            VarSpec::output("w_m", "rad/s").describe("motor speed"),
            VarSpec::output("w_l", "rad/s").describe("load speed"),
            VarSpec::output("phi_m", "rad").describe("motor angle"),
            VarSpec::output("phi_l", "rad").describe("load angle"),
            VarSpec::output("tau_s", "N.m").describe("shaft torque Ks (phi_m - phi_l) + b (w_m - w_l)"),
            VarSpec::local("w_r", "rad/s").describe("undamped resonance sqrt(Ks (1/Jm + 1/Jl))"),
            VarSpec::local("w_a", "rad/s").describe("undamped antiresonance sqrt(Ks / Jl)"),
        ],
    )
});

impl Block for TwoMass {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        let (jm, jl, ks, b) = (v[Self::JM], v[Self::JL], v[Self::KS], v[Self::B]);
        self.p.ks = ks;
        self.p.b = b;
        self.zoh.set_model(Self::state_space(jm, jl, ks, b, v[Self::BM], v[Self::BL]));
        Ok(())
    }
    fn initialize(&mut self, _t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.s = kernel::State::new(v[Self::PHI_M0], v[Self::W_M0], v[Self::PHI_L0], v[Self::W_L0]);
        let plant = torsion_design::TwoMass { jm: v[Self::JM], jl: v[Self::JL], ks: v[Self::KS], b: v[Self::B] };
        v[Self::W_R] = plant.wr();
        v[Self::W_A] = plant.wa();
        self.write_outputs(v);
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.zoh.ensure_fixed(h, &mut self.p.zoh)?;
        kernel::step(&self.p, &mut self.s, v[Self::TAU_M], v[Self::TAU_L]);
        self.write_outputs(v);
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
pub(crate) mod tests {
    use super::*;
    use nalgebra::Complex;
    use torsion_core::Instance;

    type C = Complex<f64>;

    pub(crate) fn plant(params: &[(&str, f64)]) -> Instance {
        let mut p = Instance::new("plant", Box::new(TwoMass::new()));
        for (name, x) in params {
            p.set(name, *x).unwrap();
        }
        p
    }

    fn outs(p: &mut Instance) -> [f64; 5] {
        ["w_m", "w_l", "phi_m", "phi_l", "tau_s"].map(|n| p.get(n).unwrap())
    }

    /// Closed-form response of the two-mass system without friction (bm = bl = 0),
    /// derived by hand: the centre-of-inertia angle ψ = (Jm φm + Jl φl)/J moves as a
    /// rigid body, J ψ̈ = τm + τl; the twist θ = φm − φl is a damped oscillator
    /// θ̈ + 2σ θ̇ + ωn² θ = τm/Jm − τl/Jl, with ωn² = Ks J/(Jm Jl) (001 eq. 4) and
    /// 2σ = b J/(Jm Jl). Returns [ωm, ωl, φm, φl] at t for constant torques.
    #[allow(clippy::too_many_arguments)]
    fn closed_form(jm: f64, jl: f64, ks: f64, b: f64, x0: [f64; 4], tm: f64, tl: f64, t: f64) -> [f64; 4] {
        let [phm0, wm0, phl0, wl0] = x0;
        let j = jm + jl;
        let psi = (jm * phm0 + jl * phl0) / j + (jm * wm0 + jl * wl0) / j * t + (tm + tl) * t * t / (2.0 * j);
        let dpsi = (jm * wm0 + jl * wl0) / j + (tm + tl) * t / j;
        let wn2 = ks * j / (jm * jl);
        let sigma = b * j / (2.0 * jm * jl);
        let wd = (wn2 - sigma * sigma).sqrt();
        let theta_ss = (tm / jm - tl / jl) / wn2;
        let (e0, de0) = (phm0 - phl0 - theta_ss, wm0 - wl0);
        let (c, s, decay) = ((wd * t).cos(), (wd * t).sin(), (-sigma * t).exp());
        let theta = theta_ss + decay * (e0 * c + (de0 + sigma * e0) / wd * s);
        let dtheta = decay * (de0 * c - (wn2 * e0 + sigma * de0) / wd * s);
        [dpsi + jl / j * dtheta, dpsi - jm / j * dtheta, psi + jl / j * theta, psi - jm / j * theta]
    }

    /// Polynomial with real coefficients, highest power first.
    pub(crate) fn peval(c: &[f64], s: C) -> C {
        c.iter().fold(C::new(0.0, 0.0), |acc, &a| acc * s + a)
    }
    fn pderiv(c: &[f64]) -> Vec<f64> {
        let n = c.len() - 1;
        c[..n].iter().enumerate().map(|(i, &a)| a * (n - i) as f64).collect()
    }
    /// Roots by Durand–Kerner iteration followed by Newton polishing (independent
    /// of any matrix function).
    pub(crate) fn roots(c: &[f64]) -> Vec<C> {
        let n = c.len() - 1;
        let mono: Vec<f64> = c.iter().map(|a| a / c[0]).collect();
        let mut z: Vec<C> = (0..n).map(|i| C::new(0.4, 0.9).powu(i as u32) * 10.0).collect();
        for _ in 0..2000 {
            for i in 0..n {
                let mut d = C::new(1.0, 0.0);
                for k in 0..n {
                    if k != i {
                        d *= z[i] - z[k];
                    }
                }
                let step = peval(&mono, z[i]) / d;
                z[i] -= step;
            }
        }
        let dc = pderiv(c);
        for zi in z.iter_mut() {
            for _ in 0..5 {
                *zi -= peval(c, *zi) / peval(&dc, *zi);
            }
        }
        z
    }

    /// Residues of N(s)/(s D(s)) at 0 and at the (simple) roots of D: the step
    /// response is y(t) = r0 + Σ r_i e^{p_i t}.
    fn step_residues(num: &[f64], den: &[f64]) -> (f64, Vec<(C, C)>) {
        let r0 = num[num.len() - 1] / den[den.len() - 1];
        let dd = pderiv(den);
        let poles = roots(den);
        (r0, poles.into_iter().map(|p| (p, peval(num, p) / (p * peval(&dd, p)))).collect())
    }

    /// Denominator of 001 eqs. 8–9, highest power first.
    fn den_eq8(jm: f64, jl: f64, k: f64, b: f64, bm: f64, bl: f64) -> [f64; 4] {
        [jl * jm, jl * (b + bm) + jm * (b + bl), bm * (bl + b) + k * (jm + jl) + bl * b, k * (bl + bm)]
    }

    #[test]
    fn spec_is_valid_and_outputs_depend_on_state_only() {
        assert_eq!(SPEC.validate(), Ok(()));
        assert!(!SPEC.has_feedthrough());
        assert!(SPEC.variable_step);
        for (name, vr) in [("Jm", TwoMass::JM), ("tau_l", TwoMass::TAU_L), ("tau_s", TwoMass::TAU_S)] {
            assert_eq!(SPEC.vr(name), Some(vr as u32));
        }
        assert_eq!(SPEC.vr("w_a"), Some(TwoMass::W_A as u32));
    }

    #[test]
    fn free_undamped_twist_oscillates_at_omega_n_of_eq_4() {
        // 001 eq. 4: ωn = √(k (Il + Im)/(Il Im)); free response from a twisted,
        // spinning initial state, b = bm = bl = 0: θ(t) = θ0 cos ωn t + θ̇0/ωn sin ωn t.
        let (jm, jl, ks) = (2e-3, 5e-3, 3.0);
        let x0 = [0.02, 0.7, -0.01, 0.1];
        let mut p = plant(&[
            ("Jm", jm),
            ("Jl", jl),
            ("Ks", ks),
            ("phi_m0", x0[0]),
            ("w_m0", x0[1]),
            ("phi_l0", x0[2]),
            ("w_l0", x0[3]),
        ]);
        p.initialize(0.0).unwrap();
        let wn = (ks * (jl + jm) / (jl * jm)).sqrt();
        assert!((p.get("w_r").unwrap() - wn).abs() < 1e-12 * wn);
        let (th0, dth0) = (x0[0] - x0[2], x0[1] - x0[3]);
        let mut worst: f64 = 0.0;
        for k in 1..=2000 {
            p.step(1e-3).unwrap();
            let t = k as f64 * 1e-3;
            let o = outs(&mut p);
            let dtheta = -th0 * wn * (wn * t).sin() + dth0 * (wn * t).cos();
            worst = worst.max((o[0] - o[1] - dtheta).abs());
            let want = closed_form(jm, jl, ks, 0.0, x0, 0.0, 0.0, t);
            for i in 0..4 {
                worst = worst.max((o[i] - want[i]).abs());
            }
            assert!((o[4] - ks * (o[2] - o[3])).abs() < 1e-12, "tau_s = Ks (phi_m - phi_l) with b = 0");
        }
        assert!(worst < 1e-11, "max |error| = {worst:e}");
    }

    #[test]
    fn step_response_matches_rigid_ramp_plus_resonance_mode() {
        // Hand-derived closed form (see `closed_form`), with and without shaft damping,
        // motor and load torque steps and a non-zero initial state.
        let (jm, jl, ks) = (2.18693e-3, 5.7613e-3, 0.6126);
        for b in [0.0, 2e-3] {
            let x0 = [0.1, -0.5, 0.05, 0.2];
            let (tm, tl) = (0.8, -0.3);
            let mut p = plant(&[
                ("Jm", jm),
                ("Jl", jl),
                ("Ks", ks),
                ("b", b),
                ("phi_m0", x0[0]),
                ("w_m0", x0[1]),
                ("phi_l0", x0[2]),
                ("w_l0", x0[3]),
                ("tau_m", tm),
                ("tau_l", tl),
            ]);
            p.initialize(0.0).unwrap();
            let mut worst: f64 = 0.0;
            for k in 1..=3000 {
                p.step(1e-3).unwrap();
                let t = k as f64 * 1e-3;
                let o = outs(&mut p);
                let want = closed_form(jm, jl, ks, b, x0, tm, tl, t);
                for i in 0..4 {
                    worst = worst.max((o[i] - want[i]).abs() / (1.0 + want[i].abs()));
                }
                let tau_s = ks * (o[2] - o[3]) + b * (o[0] - o[1]);
                assert!((o[4] - tau_s).abs() < 1e-9 * (1.0 + tau_s.abs()));
            }
            assert!(worst < 1e-11, "b = {b}: max relative error {worst:e}");
        }
    }

    #[test]
    fn constant_torque_ramps_both_speeds_at_tau_over_total_inertia() {
        // DC behaviour of 001 eq. 3 (pole at s = 0, gain 1/(Im + Il)): without friction
        // the momentum Jm ωm + Jl ωl = (τm + τl) t exactly, whatever the oscillation.
        let (jm, jl) = (1e-3, 3e-3);
        let mut p = plant(&[("Jm", jm), ("Jl", jl), ("Ks", 5.0), ("b", 0.01), ("tau_m", 0.5), ("tau_l", 0.1)]);
        p.initialize(0.0).unwrap();
        for k in 1..=1000 {
            p.step(1e-3).unwrap();
            let t = k as f64 * 1e-3;
            let mom = jm * p.get("w_m").unwrap() + jl * p.get("w_l").unwrap();
            assert!((mom - 0.6 * t).abs() < 1e-13, "t = {t}: momentum {mom}");
        }
        // after the shaft oscillation (σ = b J/(2 Jm Jl) = 6.7 1/s) decays both speeds ramp at τ/J
        let (wm, wl) = (p.get("w_m").unwrap(), p.get("w_l").unwrap());
        let ramp = 0.6 / (jm + jl);
        assert!((wm - ramp).abs() < 1e-2 * ramp && (wl - ramp).abs() < 1e-2 * ramp, "{wm} {wl} vs {ramp}");
    }

    #[test]
    fn friction_step_response_matches_eqs_8_and_9_by_partial_fractions() {
        // 001 eqs. 8–9: the step responses are the inverse Laplace transforms of
        // P1(s)/s and P2(s)/s, computed from the printed coefficients by residues.
        let (jm, jl, k, b, bm, bl) = (2e-3, 4e-3, 2.0, 4e-3, 0.02, 0.01);
        let tm = 0.3;
        let den = den_eq8(jm, jl, k, b, bm, bl);
        let (r0m, rm) = step_residues(&[jl, b + bl, k], &den);
        let (r0l, rl) = step_residues(&[b, k], &den);
        let step = |r0: f64, r: &[(C, C)], t: f64| tm * (r0 + r.iter().map(|(p, ri)| ri * (p * t).exp()).sum::<C>().re);
        let mut p = plant(&[("Jm", jm), ("Jl", jl), ("Ks", k), ("b", b), ("bm", bm), ("bl", bl), ("tau_m", tm)]);
        p.initialize(0.0).unwrap();
        let mut worst: f64 = 0.0;
        for i in 1..=2000 {
            p.step(1e-3).unwrap();
            let t = i as f64 * 1e-3;
            worst = worst.max((p.get("w_m").unwrap() - step(r0m, &rm, t)).abs());
            worst = worst.max((p.get("w_l").unwrap() - step(r0l, &rl, t)).abs());
        }
        assert!(worst < 1e-12 * tm * r0m, "max |error| = {worst:e}");
        // DC gain of eq. 8: ωm(∞) = ωl(∞) = τ/(bm + bl)
        assert!((r0m - 1.0 / (bm + bl)).abs() < 1e-12 * r0m && (r0l - r0m).abs() < 1e-12 * r0m);
    }

    #[test]
    fn steady_speed_with_friction_is_tau_over_bm_plus_bl() {
        // DC of 001 eq. 8: P1(0) = k/(k (bl + bm)); the shaft then carries τs = bl ω − τl.
        let (bm, bl, tm, tl) = (0.05, 0.03, 0.4, -0.08);
        let mut p =
            plant(&[("Jm", 1e-3), ("Jl", 2e-3), ("Ks", 4.0), ("bm", bm), ("bl", bl), ("tau_m", tm), ("tau_l", tl)]);
        p.initialize(0.0).unwrap();
        for _ in 0..1000 {
            p.step(0.01).unwrap(); // 10 s ≫ J/(bm + bl) = 37.5 ms
        }
        let w = (tm + tl) / (bm + bl);
        let o = outs(&mut p);
        assert!((o[0] - w).abs() < 1e-9 * w && (o[1] - w).abs() < 1e-9 * w, "{o:?} vs {w}");
        assert!((o[4] - (bl * w - tl)).abs() < 1e-9, "tau_s = {} vs {}", o[4], bl * w - tl);
    }

    #[test]
    fn held_sinusoid_matches_zoh_equivalent_of_eq_8_and_notches_at_omega_z() {
        // Exact ZOH frequency response from 001 eq. 8: with P1(s)/s = r0/s + Σ r_i/(s − p_i),
        // Gd(z) = (1 − z⁻¹) Z{step samples} = r0 + Σ r_i (z − 1)/(z − e^{p_i h}).
        // A held input u_k = cos(ω k h) gives, once the transient has decayed,
        // ωm(k h) = Re(Gd(e^{iωh}) e^{iωkh}) exactly. With b = bl = 0 the numerator of
        // eq. 8 is Jl s² + Ks: P1(±iω_z) = 0 at ω_z = √(Ks/Jl) (001 eq. 4), and the ZOH
        // response there only keeps the O(h²) alias terms of the staircase.
        let (jm, jl, k, bm, h) = (2e-3, 4e-3, 1.0, 0.05, 1e-3);
        let den = den_eq8(jm, jl, k, 0.0, bm, 0.0);
        let (r0, res) = step_residues(&[jl, 0.0, k], &den);
        let gd = |w: f64| {
            let z = C::new(0.0, w * h).exp();
            r0 + res.iter().map(|(p, r)| r * (z - 1.0) / (z - (p * h).exp())).sum::<C>()
        };
        assert!(res.iter().all(|(p, _)| p.re < -6.0), "poles decay fast enough: {res:?}");
        let wz = (k / jl).sqrt();
        let mut gains = Vec::new();
        for w in [0.5 * wz, wz, 2.0 * wz, 40.0] {
            let mut p = plant(&[("Jm", jm), ("Jl", jl), ("Ks", k), ("bm", bm)]);
            p.initialize(0.0).unwrap();
            let g = gd(w);
            let mut worst: f64 = 0.0;
            for i in 0..8000 {
                p.set("tau_m", (w * i as f64 * h).cos()).unwrap();
                p.step(h).unwrap();
                if i >= 7000 {
                    // 7 s · 6 1/s: transient below e^{-42}
                    let want = (g * C::new(0.0, w * (i + 1) as f64 * h).exp()).re;
                    worst = worst.max((p.get("w_m").unwrap() - want).abs());
                }
            }
            assert!(worst < 1e-12 * r0, "omega = {w}: max |error| {worst:e}, |Gd| = {}", g.norm());
            gains.push(g.norm());
        }
        // the notch: |Gd(e^{iω_z h})| is tiny compared with its neighbours
        assert!(gains[1] < 1e-4 * gains[0] && gains[1] < 1e-4 * gains[2], "{gains:?}");
        // and it vanishes as h² (ZOH staircase aliases only): halving h quarters it
        let g_half = {
            let h2 = h / 2.0;
            let z = C::new(0.0, wz * h2).exp();
            (r0 + res.iter().map(|(p, r)| r * (z - 1.0) / (z - (p * h2).exp())).sum::<C>()).norm()
        };
        assert!((g_half / gains[1] - 0.25).abs() < 0.01, "ratio {}", g_half / gains[1]);
    }

    #[test]
    fn zoh_result_does_not_depend_on_the_step_size() {
        let set = [("Jm", 1.5e-3), ("Jl", 4e-3), ("Ks", 2.0), ("b", 1e-3), ("bm", 2e-3), ("bl", 1e-3)];
        let run = |h: f64, n: usize| {
            let mut p = plant(&set);
            p.set("tau_m", 0.7).unwrap();
            p.set("tau_l", -0.2).unwrap();
            p.initialize(0.0).unwrap();
            for _ in 0..n {
                p.step(h).unwrap();
            }
            outs(&mut p)
        };
        let (a, b) = (run(1e-3, 1000), run(1e-4, 10000));
        for i in 0..5 {
            assert!((a[i] - b[i]).abs() < 1e-11 * (1.0 + a[i].abs()), "output {i}: {} vs {}", a[i], b[i]);
        }
    }

    #[test]
    fn changing_the_step_size_mid_run_recomputes_the_discretization() {
        let (jm, jl, ks, b) = (2e-3, 3e-3, 1.0, 1e-3);
        let mut p = plant(&[("Jm", jm), ("Jl", jl), ("Ks", ks), ("b", b), ("tau_m", 0.2)]);
        p.initialize(0.0).unwrap();
        let mut t = 0.0;
        for k in 0..600 {
            let h = [1e-3, 2.5e-4, 5e-3][k % 3];
            p.step(h).unwrap();
            t += h;
        }
        let want = closed_form(jm, jl, ks, b, [0.0; 4], 0.2, 0.0, p.time());
        assert!((p.time() - t).abs() < 1e-12);
        let o = outs(&mut p);
        for i in 0..4 {
            assert!((o[i] - want[i]).abs() < 1e-9 * (1.0 + want[i].abs()), "{i}: {} vs {}", o[i], want[i]);
        }
    }

    #[test]
    fn snapshot_restore_continues_identically() {
        let set = [("Jm", 1e-3), ("Jl", 2e-3), ("Ks", 1.0), ("b", 1e-3), ("tau_m", 0.3)];
        let mut a = plant(&set);
        a.initialize(0.0).unwrap();
        for _ in 0..50 {
            a.step(1e-3).unwrap();
        }
        let snap = a.snapshot().unwrap();
        assert_eq!(snap.internal.len(), 4);
        a.step(1e-3).unwrap();
        let mut b = plant(&[]);
        b.restore(&snap).unwrap();
        b.step(1e-3).unwrap();
        assert_eq!(outs(&mut a), outs(&mut b));
    }

    #[test]
    fn non_physical_parameters_are_rejected_with_the_range() {
        let mut p = plant(&[]);
        let e = p.set("Jm", 0.0).unwrap_err().to_string();
        assert!(e.contains("Jm = 0") && e.contains("(0, inf)"), "{e}");
        let e = p.set("bl", -1e-3).unwrap_err().to_string();
        assert!(e.contains("bl") && e.contains("[0, inf)"), "{e}");
        assert!(p.set("Ks", f64::NAN).is_err());
        assert!(p.set("tau_m", f64::INFINITY).is_err());
    }

    /// Found by the FMU fuzz target: `b/Jm` ≈ 1e310 made the ZOH's matrix exponential loop
    /// forever. A non-finite model is now an error of the step, and so is one stiffer than the
    /// exponential computes faithfully (`b = 1e20` moved the masses 500× too slowly);
    /// `b = 1e6` is stiff and still exact in the momentum `Jm ωm + Jl ωl = τm t`.
    #[test]
    fn a_plant_too_stiff_for_its_discretization_is_an_error_of_the_step_not_a_hang() {
        let cases = [(1e-10, 1e300, "argument = -inf is not finite"), (1.0, 1e20, "(balanced) = 1.89572e19")];
        for (jm, b, msg) in cases {
            let mut p = plant(&[("Jm", jm), ("b", b), ("tau_m", 1.0)]);
            p.initialize(0.0).unwrap();
            let e = p.step(1e-3).unwrap_err().to_string();
            assert!(e.contains("ZOH discretization at h = 0.001") && e.contains(msg), "b = {b}: {e}");
        }
        let mut p = plant(&[("Jm", 1.0), ("b", 1e6), ("tau_m", 1.0)]);
        p.initialize(0.0).unwrap();
        p.step(1e-3).unwrap();
        let jl = p.get("Jl").unwrap();
        let momentum = p.get("w_m").unwrap() + jl * p.get("w_l").unwrap();
        assert!((momentum - 1e-3).abs() < 1e-12, "{momentum}");
    }
}
