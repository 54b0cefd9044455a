//! `Friction`: viscous + Coulomb + Stribeck friction on one body, with Karnopp stick–slip for fixed
//! steps or a regularized (tanh) law.
//!
//! 000 Sec. IV: the bench's friction load is adjustable (set to its minimum except in the
//! robustness experiment); this block adds it to an `Inertia`.
//!
//! # Slip law (SI units)
//! ```text
//!   g(ω)  = Fc + (Fs − Fc) exp(−(ω/ws)²)                      Stribeck curve (N.m)
//!   τslip = −sign(ω) g(ω) − bv ω
//! ```
//! - `bv` (N.m.s/rad, ≥ 0): viscous coefficient; `Fc` (N.m, ≥ 0): Coulomb level; `Fs` (N.m, ≥ Fc):
//!   static (breakaway) level; `ws` (rad/s, > 0): Stribeck speed;
//! - input `w` (rad/s, must be connected): speed of the body; inputs `tau_drive`, `tau_drive2`
//!   (N.m, start 0, summed to `τd`): the sum of all *other* external torques on the body, wired from
//!   the same sources as the body's other torque inputs (two inputs so a drive and a shaft need no
//!   summing block);
//! - outputs `tau` (N.m): friction torque on the body (positive accelerates it; wire it into an
//!   `Inertia` torque input), `stuck` (boolean, 1 while the Karnopp stick branch is active). Both are
//!   direct feedthrough on `w`, `tau_drive`, `tau_drive2`.
//!
//! # `model = 0`: Karnopp stick–slip (default)
//! ```text
//!   |ω| < w_stick and |τd| ≤ Fs:  τ = clamp(−τd − Fs ω / w_stick, −Fs, Fs),   stuck = 1
//!   |ω| < w_stick and |τd| > Fs:  τ = −sign(τd) g(ω) − bv ω                 (breakaway)
//!   |ω| ≥ w_stick:                τ = τslip
//! ```
//! At `ω = 0` the stick branch is exactly `−τd`, so a body at rest under a drive below breakaway
//! gets a net torque of exactly zero and stays exactly at rest (the `Inertia` adds `τd + (−τd) = 0`).
//! The extra term `−Fs ω / w_stick` (bounded by the clip) removes the residual speed with which a
//! decelerating body enters the band; without it the body would creep on for ever at that speed.
//! With the held torque the residual speed is multiplied by `1 − h Fs/(J w_stick)` per step.
//! The body's own viscous `b` (in `Inertia`) is zero at rest and need not be part of `τd`.
//!
//! # `model = 1`: regularized law (no stick state)
//! ```text
//!   τ = −tanh(ω/eps) g(ω) − bv ω,     stuck = 0
//! ```
//! Smooth and memoryless, but a body under a constant drive `|τd| < Fs` creeps at the speed
//! `ω*` solving `tanh(ω*/eps) g(ω*) + bv ω* = τd` (≈ `eps·atanh(τd/Fs)` for `eps ≪ ws`).
//!
//! # Fixed-step limits (explicit coupling with an `Inertia` of inertia `J`, step `h`)
//! - Karnopp capture: a body decelerating through zero changes speed by at most
//!   `Δω = h (Fs + |τd| + bv w_stick)/J` per step; it lands in the band (width `2 w_stick`) only if
//!   `Δω < 2 w_stick`. Take **`w_stick ≳ h (Fs + |τd|)/J`** (factor 2 margin); a narrower band lets the
//!   speed jump over it and chatter around zero (test
//!   `narrow_karnopp_band_lets_the_speed_jump_over_and_chatter`). The same bound makes the in-band
//!   residual-speed decay stable (`h Fs/(J w_stick) < 2`) and monotone (`≤ 1`).
//! - Regularized: the slope `Fs/eps` at zero speed acts as a viscous coefficient:
//!   stable iff `h Fs/(J eps) < 2`, i.e. `eps > h Fs/(2J)`.
//! - Viscous term: `h bv/J < 2` (explicit viscous coupling).

use std::sync::LazyLock;
use torsion_core::{Block, BlockError, BlockSpec, VarSpec};
use torsion_kernels::{friction as kernel, StdMath};

/// Friction law selector (`model` parameter): `Karnopp` (`model = 0`, stick–slip) or `Tanh`
/// (`model = 1`, `tanh(ω/eps)` regularization, no stick state).
pub use torsion_kernels::friction::Model as FrictionModel;

/// Viscous + Coulomb + Stribeck friction with Karnopp stiction or tanh regularization (kernel
/// [`torsion_kernels::friction`]).
#[derive(Debug, Clone, Default)]
pub struct Friction {
    p: kernel::Params,
}

impl Friction {
    /// Parameter `bv`: viscous friction coefficient (N·m·s/rad, ≥ 0).
    pub const BV: usize = 0;
    /// Parameter `Fc`: Coulomb friction torque (N·m, ≥ 0).
    pub const FC: usize = 1;
    /// Parameter `Fs`: static (breakaway) friction torque (N·m, ≥ `Fc`).
    pub const FS: usize = 2;
    /// Parameter `ws`: Stribeck speed (rad/s, > 0).
    pub const WS: usize = 3;
    /// Parameter `w_stick`: half-width of the Karnopp stick band `|ω| < w_stick` (rad/s, > 0).
    pub const W_STICK: usize = 4;
    /// Parameter `model` (integer): 0 Karnopp stick–slip, 1 tanh-regularized ([`FrictionModel`]).
    pub const MODEL: usize = 5;
    /// Parameter `eps`: smoothing speed of the regularized law (rad/s, > 0).
    pub const EPS: usize = 6;
    /// Input `w`: speed ω of the body (rad/s); must be connected.
    pub const W: usize = 7;
    /// Input `tau_drive`: other external torques on the body, summed with `tau_drive2` into τd (N·m).
    pub const TAU_DRIVE: usize = 8;
    /// Input `tau_drive2`: other external torques on the body, summed with `tau_drive` into τd (N·m).
    pub const TAU_DRIVE2: usize = 9;
    /// Output `tau`: friction torque on the body (N·m, positive accelerates it).
    pub const TAU: usize = 10;
    /// Output `stuck` (boolean): 1 while the Karnopp stick branch is active.
    pub const STUCK: usize = 11;

    /// A friction element whose parameters come from the value vector at `configure`.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stribeck curve `g(ω) = Fc + (Fs − Fc) exp(−(ω/ws)²)`.
    pub fn stribeck(&self, w: f64) -> f64 {
        kernel::stribeck::<StdMath>(&self.p, w)
    }

    /// Friction torque on the body and the stick flag, for speed `w` and other torques `tau_d`.
    pub fn law(&self, w: f64, tau_d: f64) -> (f64, bool) {
        kernel::law::<StdMath>(&self.p, w, tau_d)
    }
}

const INPUTS: [usize; 3] = [Friction::W, Friction::TAU_DRIVE, Friction::TAU_DRIVE2];

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Friction",
        "viscous + Coulomb + Stribeck friction, Karnopp stick-slip (model 0) or tanh-regularized (model 1)",
        vec![
            VarSpec::param("bv", "N.m.s/rad", 0.0).non_negative().describe("viscous friction coefficient"),
            VarSpec::param("Fc", "N.m", 0.0).non_negative().describe("Coulomb friction torque"),
            VarSpec::param("Fs", "N.m", 0.0).non_negative().describe("static (breakaway) friction torque, >= Fc"),
            VarSpec::param("ws", "rad/s", 0.1).positive().describe("Stribeck speed"),
            VarSpec::param("w_stick", "rad/s", 1e-3).positive().describe("Karnopp stick band |w| < w_stick"),
            VarSpec::param("model", "", 0.0)
                .integer()
                .range(0.0, 1.0)
                .describe("0: Karnopp stick-slip, 1: tanh(w/eps) regularized"),
            VarSpec::param("eps", "rad/s", 1e-2).positive().describe("smoothing speed of the regularized law"),
            VarSpec::input("w", "rad/s", 0.0).no_start().describe("speed of the body"),
            VarSpec::input("tau_drive", "N.m", 0.0).describe("other torques on the body (summed with tau_drive2)"),
            VarSpec::input("tau_drive2", "N.m", 0.0).describe("other torques on the body (summed with tau_drive)"),
            VarSpec::output("tau", "N.m").feedthrough(&INPUTS).describe("friction torque on the body"),
            VarSpec::output("stuck", "").boolean().feedthrough(&INPUTS).describe("1 while sticking (Karnopp)"),
        ],
    )
});

impl Block for Friction {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        if v[Self::FS] < v[Self::FC] {
            return Err(BlockError::inconsistent(format!(
                "static friction Fs = {} must be >= Coulomb friction Fc = {}",
                v[Self::FS],
                v[Self::FC]
            )));
        }
        let m = v[Self::MODEL];
        let model = if m == 0.0 {
            FrictionModel::Karnopp
        } else if m == 1.0 {
            FrictionModel::Tanh
        } else {
            return Err(BlockError::out_of_range("model", m, "0 (Karnopp) or 1 (tanh regularized)"));
        };
        self.p = kernel::Params {
            bv: v[Self::BV],
            fc: v[Self::FC],
            fs: v[Self::FS],
            ws: v[Self::WS],
            w_stick: v[Self::W_STICK],
            model,
            eps: v[Self::EPS],
        };
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.evaluate(t0, v)?;
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let (tau, stuck) = self.law(v[Self::W], v[Self::TAU_DRIVE] + v[Self::TAU_DRIVE2]);
        v[Self::TAU] = tau;
        v[Self::STUCK] = if stuck { 1.0 } else { 0.0 };
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.evaluate(t + h, v)?;
        Ok(())
    }
    fn state(&mut self, _out: &mut Vec<f64>) -> Result<(), BlockError> {
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        torsion_core::restore_into(&mut [], s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mech::inertia::Inertia;
    use torsion_core::Instance;

    fn friction(params: &[(&str, f64)]) -> Instance {
        let mut f = Instance::new("fr", Box::new(Friction::new()));
        for (n, x) in params {
            f.set(n, *x).unwrap();
        }
        f.initialize(0.0).unwrap();
        f
    }

    fn at(f: &mut Instance, w: f64, tau_d: f64) -> (f64, f64) {
        f.set("w", w).unwrap();
        f.set("tau_drive", tau_d).unwrap();
        (f.get("tau").unwrap(), f.get("stuck").unwrap())
    }

    /// Body J (b = 0) under a drive `drive(t)` and the friction block, hand-coupled;
    /// returns the trace of (t, φ, ω, stuck) at the communication points after each step.
    fn run(j: f64, w0: f64, h: f64, n: usize, params: &[(&str, f64)], drive: impl Fn(f64) -> f64) -> Vec<[f64; 4]> {
        let mut body = Instance::new("body", Box::new(Inertia::new()));
        body.set("J", j).unwrap();
        body.set("w0", w0).unwrap();
        body.initialize(0.0).unwrap();
        let mut f = friction(params);
        let mut trace = Vec::with_capacity(n);
        for k in 0..n {
            let t = k as f64 * h;
            let d = drive(t);
            f.set("w", body.get("w").unwrap()).unwrap();
            f.set("tau_drive", d).unwrap();
            body.set("tau1", d).unwrap();
            body.set("tau3", f.get("tau").unwrap()).unwrap();
            let stuck = f.get("stuck").unwrap();
            body.step(h).unwrap();
            f.step(h).unwrap();
            trace.push([t + h, body.get("phi").unwrap(), body.get("w").unwrap(), stuck]);
        }
        trace
    }

    const J: f64 = 0.01;
    const H: f64 = 1e-3;
    const FC: f64 = 0.1;
    const FS: f64 = 0.15;

    #[test]
    fn spec_is_valid_and_parameters_are_checked() {
        assert_eq!(SPEC.validate(), Ok(()));
        for o in [Friction::TAU, Friction::STUCK] {
            assert_eq!(SPEC.vars[o].depends_on, vec![7, 8, 9]);
        }
        assert!(!SPEC.vars[Friction::W].has_start, "the body speed must be connected");
        let mut f = Instance::new("fr", Box::new(Friction::new()));
        f.set("Fc", 0.2).unwrap();
        f.set("Fs", 0.1).unwrap();
        let e = f.initialize(0.0).unwrap_err().to_string();
        assert!(e.contains("Fs = 0.1") && e.contains("Fc = 0.2"), "{e}");
        let mut f = Instance::new("fr", Box::new(Friction::new()));
        assert!(f.set("model", 2.0).is_err() && f.set("model", 0.5).is_err());
        assert!(f.set("ws", 0.0).is_err() && f.set("w_stick", 0.0).is_err() && f.set("bv", -1.0).is_err());
    }

    #[test]
    fn coulomb_friction_opposes_motion() {
        for model in [0.0, 1.0] {
            let mut f = friction(&[("Fc", FC), ("Fs", FC), ("model", model), ("eps", 1e-4), ("w_stick", 1e-3)]);
            for w in [-100.0, -3.0, -0.01, 0.01, 3.0, 100.0] {
                for tau_d in [-1.0, -0.05, 0.0, 0.05, 1.0] {
                    let (tau, stuck) = at(&mut f, w, tau_d);
                    assert!(tau * w < 0.0, "model {model}: friction {tau} at ω {w}");
                    assert!((tau + w.signum() * FC).abs() < 1e-12, "pure Coulomb −Fc sign(ω): {tau}");
                    assert_eq!(stuck, 0.0);
                }
            }
        }
    }

    #[test]
    fn stribeck_curve_values() {
        // τ = −sign(ω)(Fc + (Fs − Fc) exp(−(ω/ws)²)) − bv ω with Fc 1, Fs 1.5, ws 0.2, bv 0.05
        let mut f = friction(&[("Fc", 1.0), ("Fs", 1.5), ("ws", 0.2), ("bv", 0.05), ("w_stick", 1e-3)]);
        let e = std::f64::consts::E;
        for (w, g) in
            [(0.2, 1.0 + 0.5 / e), (0.4, 1.0 + 0.5 / e.powi(4)), (0.1, 1.0 + 0.5 * (-0.25f64).exp()), (5.0, 1.0)]
        {
            for s in [1.0, -1.0] {
                let (tau, _) = at(&mut f, s * w, 0.0);
                assert!((tau - (-s * g - 0.05 * s * w)).abs() < 1e-12, "ω {}: {tau}", s * w);
            }
        }
        // the magnitude falls from Fs (just outside the band) towards Fc (bv ω aside)
        let (near, _) = at(&mut f, 1.0001e-3, 0.0);
        assert!((near + 1.5).abs() < 1e-4, "≈ −Fs just above the band: {near}");
        let mut last = f64::INFINITY;
        for k in 1..50 {
            let w = 0.02 * k as f64;
            let (tau, _) = at(&mut f, w, 0.0);
            let g = -tau - 0.05 * w;
            assert!(g < last && g > 1.0, "Stribeck g decreasing towards Fc: {g}");
            last = g;
        }
    }

    #[test]
    fn drive_below_breakaway_keeps_the_body_exactly_at_rest() {
        let w_stick = H * 2.0 * FS / J;
        let params = [("Fc", FC), ("Fs", FS), ("ws", 0.1), ("bv", 0.01), ("w_stick", w_stick)];
        let drives: [fn(f64) -> f64; 3] = [|_| 0.9 * FS, |_| -0.99 * FS, |t| FS * (20.0 * t).sin()];
        for drive in drives {
            let trace = run(J, 0.0, H, 5000, &params, drive);
            for [t, phi, w, stuck] in trace {
                assert_eq!((phi, w, stuck), (0.0, 0.0, 1.0), "at t {t}");
            }
        }
    }

    #[test]
    fn drive_above_breakaway_breaks_away_and_accelerates() {
        let w_stick = H * 2.0 * FS / J;
        let params = [("Fc", FC), ("Fs", FS), ("ws", 0.1), ("w_stick", w_stick)];
        let tau_d = 1.2 * FS;
        let trace = run(J, 0.0, H, 1000, &params, |_| tau_d);
        assert_eq!(trace[0][3], 0.0, "not stuck at breakaway");
        assert!(trace[0][2] > 0.0);
        assert!(trace.windows(2).all(|p| p[1][2] > p[0][2] && p[1][3] == 0.0), "monotone acceleration");
        // acceleration between (τd − Fs)/J (breakaway) and (τd − Fc)/J (Stribeck decayed), and → the latter
        let t_end = 1000.0 * H;
        let w_end = trace[999][2];
        assert!(w_end > (tau_d - FS) * t_end / J && w_end < (tau_d - FC) * t_end / J, "ω(1 s) = {w_end}");
        let a_late = (trace[999][2] - trace[998][2]) / H;
        assert!((a_late - (tau_d - FC) / J).abs() < 1e-9, "late acceleration {a_late}");
    }

    #[test]
    fn freely_decelerating_body_comes_to_rest_and_stays() {
        // Coulomb only (Fs = Fc): stopping time J ω0/Fc = 0.1 s, distance J ω0²/(2 Fc) = 0.05 rad.
        // Band 1.5× the recommended h Fs/J: residual speed decays by 1/3 per step.
        let w_stick = 1.5 * H * FC / J;
        let params = [("Fc", FC), ("Fs", FC), ("w_stick", w_stick)];
        let trace = run(J, 1.0, H, 3000, &params, |_| 0.0);
        let first_stuck = trace.iter().position(|s| s[3] == 1.0).expect("captured");
        let t_stop = trace[first_stuck][0] - H;
        assert!((t_stop - 0.1).abs() <= 2.0 * H, "stops at {t_stop}");
        assert!(trace[first_stuck..].iter().all(|s| s[3] == 1.0), "stays stuck");
        let [_, phi_end, w_end, _] = trace[2999];
        assert!(w_end.abs() < 1e-12, "at rest: {w_end}");
        assert!((phi_end - 0.05).abs() < 1e-4, "stopping distance {phi_end}");
        assert!((trace[1999][1] - phi_end).abs() < 1e-15, "no creep");
    }

    #[test]
    fn narrow_karnopp_band_lets_the_speed_jump_over_and_chatter() {
        // Δω = h Fc/J = 0.01 rad/s per step, band 0.1 Δω; start at 10.5 Δω ⇒ ω hits ±Δω/2, never the band.
        let dw = H * FC / J;
        let params = [("Fc", FC), ("Fs", FC), ("w_stick", 0.05 * dw)];
        let trace = run(J, 10.5 * dw, H, 300, &params, |_| 0.0);
        assert!(trace.iter().all(|s| s[3] == 0.0), "never captured");
        let tail: Vec<f64> = trace[200..].iter().map(|s| s[2]).collect();
        assert!(tail.iter().all(|w| (w.abs() - 0.5 * dw).abs() < 1e-9), "limit cycle ±Δω/2");
        assert!(tail.windows(2).all(|p| p[0] * p[1] < 0.0), "sign flips every step");
        // the recommended band captures the same motion
        let trace = run(J, 10.5 * dw, H, 300, &[("Fc", FC), ("Fs", FC), ("w_stick", dw)], |_| 0.0);
        assert!(trace[299][3] == 1.0 && trace[299][2].abs() < 1e-12);
    }

    #[test]
    fn regularized_law_is_smooth_odd_and_creeps_below_breakaway() {
        let eps = 0.05; // h Fs/(J eps) = 0.3 < 2: stable
        let params = [("Fc", FC), ("Fs", FS), ("ws", 0.2), ("bv", 0.01), ("model", 1.0), ("eps", eps)];
        let mut f = friction(&params);
        for w in [0.0, 1e-6, 0.01, 0.05, 0.3, 2.0] {
            let (tp, sp) = at(&mut f, w, 0.3);
            let (tn, _) = at(&mut f, -w, -0.3);
            let g = FC + (FS - FC) * (-(w / 0.2) * (w / 0.2)).exp();
            assert!((tp - (-(w / eps).tanh() * g - 0.01 * w)).abs() < 1e-15);
            assert_eq!(tn, -tp);
            assert_eq!(sp, 0.0, "no stick state");
        }
        // under τd = 0.5 Fs the body creeps at ω* with tanh(ω*/eps) g(ω*) + bv ω* = τd (bisection)
        let tau_d = 0.5 * FS;
        let resid = |w: f64| (w / eps).tanh() * (FC + (FS - FC) * (-(w / 0.2) * (w / 0.2)).exp()) + 0.01 * w - tau_d;
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if resid(mid) > 0.0 {
                hi = mid
            } else {
                lo = mid
            }
        }
        let trace = run(J, 0.0, H, 1000, &params, |_| tau_d);
        let w_end = trace[999][2];
        assert!((w_end - lo).abs() < 1e-9 * lo.max(1.0), "creep {w_end} vs {lo}");
        assert!(w_end > 0.5 * eps * 0.5, "really moving: ω* ≈ eps·atanh(1/2)");
    }
}
