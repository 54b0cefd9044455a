//! `Shaft`: linear torsional spring–damper between a drive side `a` and a load side `b`.
//!
//! # Equations (SI units)
//! ```text
//!   τs    = Ks (φa − φb) + b (ωa − ωb)        shaft torque (N.m), 001 eq. (1)–(2): T_s
//!   tau_a = −τs                                torque the shaft exerts on side a
//!   tau_b = +τs                                torque the shaft exerts on side b
//! ```
//! - `Ks` (N.m/rad, > 0): torsional stiffness (000 Table II lists the bench's shafts, e.g. 2.4504 N.m/rad
//!   for the 4 mm shaft); `b` (N.m.s/rad, ≥ 0): internal viscous damping of the shaft (001 `b`);
//! - inputs `phi_a`, `w_a`, `phi_b`, `w_b` (rad, rad/s, start 0): angles and speeds of the two ends;
//!   an unconnected side stays at its start value 0, i.e. clamped to ground;
//! - outputs `tau_a`, `tau_b` (N.m): the torques on each side, with the library's sign convention
//!   (positive accelerates that body), so they are wired straight into an `Inertia` torque input;
//!   `tau` = τs, positive when side a is twisted ahead of side b (drive pulling the load).
//!
//! 001 eq. (1): `Im ω̇m = Tm − k(φm − φl) − b(ωm − ωl)` and `Il ω̇l = k(φm − φl) + b(ωm − ωl) + Tl`,
//! i.e. the motor receives `tau_a` and the load `tau_b`.
//!
//! # Method
//! Memoryless: all three outputs are direct feedthrough on all four inputs and are written by
//! `evaluate`; `do_step` has nothing to advance. In a co-simulation the shaft torque is held over a
//! step, which makes the composed chain explicit and first order; stability of the coupled relative
//! mode `ω = √(Ks (1/Ja + 1/Jb))`, `2ζω = b (1/Ja + 1/Jb)` requires `ωh < 4ζ` and `ζωh < 1`
//! (undamped: a slow numerical energy gain at the relative rate `≈ ω² h / 2` per second), see [`crate::mech::inertia`].

use std::sync::LazyLock;
use torsion_core::{Block, BlockError, BlockSpec, VarSpec};
use torsion_kernels::shaft as kernel;

/// Linear torsional spring–damper (kernel [`torsion_kernels::shaft`]).
#[derive(Debug, Clone, Default)]
pub struct Shaft {
    p: kernel::Params,
}

impl Shaft {
    /// Parameter `Ks`: torsional stiffness (N·m/rad, > 0).
    pub const KS: usize = 0;
    /// Parameter `b`: internal viscous damping of the shaft (N·m·s/rad, ≥ 0).
    pub const B: usize = 1;
    /// Input `phi_a`: angle φa of the drive side a (rad).
    pub const PHI_A: usize = 2;
    /// Input `w_a`: speed ωa of the drive side a (rad/s).
    pub const W_A: usize = 3;
    /// Input `phi_b`: angle φb of the load side b (rad).
    pub const PHI_B: usize = 4;
    /// Input `w_b`: speed ωb of the load side b (rad/s).
    pub const W_B: usize = 5;
    /// Output `tau_a`: torque on side a, `−τs` (N·m).
    pub const TAU_A: usize = 6;
    /// Output `tau_b`: torque on side b, `+τs` (N·m).
    pub const TAU_B: usize = 7;
    /// Output `tau`: shaft torque `τs = Ks (φa − φb) + b (ωa − ωb)` (N·m).
    pub const TAU: usize = 8;

    /// A shaft whose parameters come from the value vector at `configure`.
    pub fn new() -> Self {
        Self::default()
    }
}

const INPUTS: [usize; 4] = [Shaft::PHI_A, Shaft::W_A, Shaft::PHI_B, Shaft::W_B];

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Shaft",
        "linear torsional spring-damper: tau = Ks (phi_a - phi_b) + b (w_a - w_b)",
        vec![
            VarSpec::param("Ks", "N.m/rad", 1.0).positive().describe("torsional stiffness"),
            VarSpec::param("b", "N.m.s/rad", 0.0).non_negative().describe("internal viscous damping"),
            VarSpec::input("phi_a", "rad", 0.0).describe("angle of the drive side a"),
            VarSpec::input("w_a", "rad/s", 0.0).describe("speed of the drive side a"),
            VarSpec::input("phi_b", "rad", 0.0).describe("angle of the load side b"),
            VarSpec::input("w_b", "rad/s", 0.0).describe("speed of the load side b"),
            VarSpec::output("tau_a", "N.m").feedthrough(&INPUTS).describe("torque on side a = -tau"),
            VarSpec::output("tau_b", "N.m").feedthrough(&INPUTS).describe("torque on side b = +tau"),
            VarSpec::output("tau", "N.m")
                .feedthrough(&INPUTS)
                .describe("shaft torque Ks (phi_a - phi_b) + b (w_a - w_b)"),
        ],
    )
});

impl Block for Shaft {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.p = kernel::Params { ks: v[Self::KS], b: v[Self::B] };
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.evaluate(t0, v)?;
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let tau = kernel::torque(&self.p, v[Self::PHI_A], v[Self::W_A], v[Self::PHI_B], v[Self::W_B]);
        v[Self::TAU] = tau;
        v[Self::TAU_A] = -tau;
        v[Self::TAU_B] = tau;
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
    use torsion_core::Instance;

    fn shaft(ks: f64, b: f64) -> Instance {
        let mut s = Instance::new("shaft", Box::new(Shaft::new()));
        s.set("Ks", ks).unwrap();
        s.set("b", b).unwrap();
        s
    }

    #[test]
    fn spec_declares_feedthrough_of_all_outputs_on_all_inputs() {
        assert_eq!(SPEC.validate(), Ok(()));
        for (i, n) in ["Ks", "b", "phi_a", "w_a", "phi_b", "w_b", "tau_a", "tau_b", "tau"].iter().enumerate() {
            assert_eq!(SPEC.vr(n), Some(i as u32), "{n}");
        }
        for o in [Shaft::TAU_A, Shaft::TAU_B, Shaft::TAU] {
            assert_eq!(SPEC.vars[o].depends_on, vec![2, 3, 4, 5]);
        }
    }

    #[test]
    fn torque_values_and_signs() {
        // 000 Table II, 4 mm shaft: Ks = 2.4504 N.m/rad; b = 0.01 N.m.s/rad.
        let mut s = shaft(2.4504, 0.01);
        s.initialize(0.0).unwrap();
        assert_eq!(s.get("tau").unwrap(), 0.0);
        for (pa, wa, pb, wb) in
            [(0.1, 0.0, 0.0, 0.0), (0.0, 0.0, 0.1, 0.0), (0.3, 2.0, -0.2, 5.0), (-1.0, -3.0, 1.0, 3.0)]
        {
            for (n, x) in [("phi_a", pa), ("w_a", wa), ("phi_b", pb), ("w_b", wb)] {
                s.set(n, x).unwrap();
            }
            let expected = 2.4504 * (pa - pb) + 0.01 * (wa - wb);
            let (tau, ta, tb) = (s.get("tau").unwrap(), s.get("tau_a").unwrap(), s.get("tau_b").unwrap());
            assert!((tau - expected).abs() < 1e-15, "{tau} vs {expected}");
            assert_eq!(ta, -tb, "action = reaction");
            assert_eq!(tb, tau);
        }
        // a twisted ahead of b (drive leads): the shaft brakes a and drives b
        for (n, x) in [("phi_a", 0.2), ("w_a", 0.0), ("phi_b", 0.0), ("w_b", 0.0)] {
            s.set(n, x).unwrap();
        }
        assert!(s.get("tau_a").unwrap() < 0.0 && s.get("tau_b").unwrap() > 0.0);
        // a faster than b with no twist: the damper alone acts the same way
        for (n, x) in [("phi_a", 0.0), ("w_a", 1.0)] {
            s.set(n, x).unwrap();
        }
        assert!(s.get("tau_a").unwrap() < 0.0 && (s.get("tau_b").unwrap() - 0.01).abs() < 1e-16);
        // outputs stay consistent through a step (memoryless)
        s.step(1e-3).unwrap();
        assert!((s.get("tau").unwrap() - 0.01).abs() < 1e-16);
    }

    #[test]
    fn parameters_are_checked() {
        let mut s = Instance::new("s", Box::new(Shaft::new()));
        assert!(s.set("Ks", 0.0).is_err());
        assert!(s.set("b", -0.1).is_err());
        assert!(s.set("phi_a", f64::INFINITY).is_err());
        let mut blk = Shaft::new();
        assert!(blk.set_state(&[]).is_ok() && blk.set_state(&[1.0]).is_err());
    }
}
