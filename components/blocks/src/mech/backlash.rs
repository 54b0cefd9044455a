//! `Backlash`: gear mesh with a dead zone (backlash) and a compliant, damped, non-adhesive contact.
//!
//! 000 Sec. IV drives the bench's torsional shaft through a 1:2 gear whose backlash angle is
//! adjustable (Fig. 15: "a large gear backlash" destabilizes the m-IPD loop). This block is that
//! mesh, referred to side a (the drive side, like all geared quantities of the library).
//!
//! # Equations (SI units)
//! ```text
//!   δ = φa − φb,   δ̇ = ωa − ωb                                 relative angle and speed
//!   p = δ − α  if δ > α;   p = δ + α  if δ < −α;   p = 0 otherwise  penetration (rad)
//!   r = min(|p| / pd, 1)                                        damping ramp, 0 at first touch
//!   τr = Km p + cm r δ̇                                          raw contact law
//!   τs = max(τr, 0) if p > 0;  min(τr, 0) if p < 0;  0 if p = 0 non-adhesive clip
//!   tau_a = −τs,  tau_b = +τs,  tau = τs
//! ```
//! - `alpha` (rad, ≥ 0): half-gap, the total free play is `2 alpha`; `Km` (N.m/rad, > 0): mesh
//!   stiffness; `cm` (N.m.s/rad, ≥ 0): mesh damping once fully engaged; `pd` (rad, > 0):
//!   penetration over which the damping ramps in linearly (a Hunt–Crossley-like law: below `pd`
//!   the damping is `cm |p|/pd`, proportional to penetration, above it the mesh is a plain
//!   spring–damper);
//! - ports as [`crate::mech::shaft`]: inputs `phi_a`, `w_a`, `phi_b`, `w_b`; outputs `tau_a`, `tau_b`
//!   (torque on each side, positive accelerates that body), `tau` = τs (positive when side a drives b
//!   forward); plus `delta` = δ (rad) and the integer `contact` ∈ {−1, 0, +1}: `+1` when δ > α (a
//!   pushes b forward on one flank), `−1` when δ < −α (the other flank), `0` inside the gap.
//!   `contact` is geometric: it stays ±1 while the clip has set the torque to zero.
//!
//! # Properties
//! - zero torque inside the gap `|δ| ≤ α`, for any δ̇;
//! - continuous in (δ, δ̇): at first touch `|τs| ≤ (Km + cm |δ̇| / pd) |p| → 0` as `p → 0`, for any
//!   approach speed (the damping term vanishes with the penetration), and the ramp joins the plain
//!   spring–damper continuously at `|p| = pd`; the clip `max(·, 0)` is continuous;
//! - odd: `τs(−δ, −δ̇) = −τs(δ, δ̇)` exactly;
//! - never adhesive: `τs · p ≥ 0`; a fast separation that would make the damper pull the teeth
//!   together gives zero torque instead;
//! - with `alpha = 0`, `cm = 0` it is the linear `Shaft` with `b = 0` (the clip never acts).
//!
//! # Method and fixed-step limits
//! Memoryless; all torque outputs are direct feedthrough on the four inputs, `delta` and `contact`
//! on the two angles. Coupled to two `Inertia` blocks with the torque held over each step, the
//! engaged mesh is a relative oscillator of frequency `ωm = √(Km (1/Ja + 1/Jb))` and damping
//! `2ζω_m = cm (1/Ja + 1/Jb)`; the explicit coupling (see [`crate::mech::inertia`]) is stable in
//! contact iff `ωm h < 4ζ` and `ζ ωm h < 1`, so at best `ωm h < 2`: `h` must stay **well below
//! `2/ωm ≤ 2/√(Km/J_min)`**, `J_min` the smaller inertia. Undamped, each impact gains energy: the
//! numerical damping `−ωm h/4` acting for the contact duration `π/ωm` gives a coefficient of
//! restitution `e ≈ exp(π ωm h/4) ≈ 1 + π ωm h/4` instead of 1 (test
//! `undamped_impact_restitution_error_is_first_order`). For well resolved impacts take
//! `h ≤ π/(20 ωm)` (20 steps per contact) and `cm` such that `ζ ≫ ωm h/4`.

use std::sync::LazyLock;
use torsion_core::{Block, BlockError, BlockSpec, VarSpec};
use torsion_kernels::backlash as kernel;

/// Gear mesh with backlash half-gap `alpha` and a non-adhesive compliant contact (kernel
/// [`torsion_kernels::backlash`]).
#[derive(Debug, Clone, Default)]
pub struct Backlash {
    p: kernel::Params,
}

impl Backlash {
    /// Parameter `alpha`: backlash half-gap α (rad, ≥ 0); the total free play is 2α.
    pub const ALPHA: usize = 0;
    /// Parameter `Km`: mesh stiffness (N·m/rad, > 0).
    pub const KM: usize = 1;
    /// Parameter `cm`: mesh damping once fully engaged (N·m·s/rad, ≥ 0).
    pub const CM: usize = 2;
    /// Parameter `pd`: penetration over which the damping ramps in linearly (rad, > 0).
    pub const PD: usize = 3;
    /// Input `phi_a`: angle φa of the drive side a (rad).
    pub const PHI_A: usize = 4;
    /// Input `w_a`: speed ωa of the drive side a (rad/s).
    pub const W_A: usize = 5;
    /// Input `phi_b`: angle φb of the load side b (rad).
    pub const PHI_B: usize = 6;
    /// Input `w_b`: speed ωb of the load side b (rad/s).
    pub const W_B: usize = 7;
    /// Output `tau_a`: torque on side a, `−τs` (N·m).
    pub const TAU_A: usize = 8;
    /// Output `tau_b`: torque on side b, `+τs` (N·m).
    pub const TAU_B: usize = 9;
    /// Output `tau`: mesh torque τs (N·m), positive when side a drives b forward.
    pub const TAU: usize = 10;
    /// Output `delta`: relative angle `δ = φa − φb` (rad).
    pub const DELTA: usize = 11;
    /// Output `contact` (integer): `+1` when `δ > α`, `−1` when `δ < −α`, `0` inside the gap.
    pub const CONTACT: usize = 12;

    /// A mesh whose parameters come from the value vector at `configure`.
    pub fn new() -> Self {
        Self::default()
    }

    /// Contact torque τs and contact flag for relative angle `delta` and speed `ddelta`.
    pub fn law(&self, delta: f64, ddelta: f64) -> (f64, i8) {
        kernel::law(&self.p, delta, ddelta)
    }
}

const INPUTS: [usize; 4] = [Backlash::PHI_A, Backlash::W_A, Backlash::PHI_B, Backlash::W_B];
const ANGLES: [usize; 2] = [Backlash::PHI_A, Backlash::PHI_B];

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Backlash",
        "gear mesh with dead zone |phi_a - phi_b| <= alpha and a non-adhesive spring-damper contact",
        vec![
            VarSpec::param("alpha", "rad", 0.0).non_negative().describe("backlash half-gap (total play 2 alpha)"),
            VarSpec::param("Km", "N.m/rad", 1.0).positive().describe("mesh stiffness"),
            VarSpec::param("cm", "N.m.s/rad", 0.0).non_negative().describe("mesh damping when fully engaged"),
            VarSpec::param("pd", "rad", 1e-4).positive().describe("penetration over which the damping ramps in"),
            VarSpec::input("phi_a", "rad", 0.0).describe("angle of the drive side a"),
            VarSpec::input("w_a", "rad/s", 0.0).describe("speed of the drive side a"),
            VarSpec::input("phi_b", "rad", 0.0).describe("angle of the load side b"),
            VarSpec::input("w_b", "rad/s", 0.0).describe("speed of the load side b"),
            VarSpec::output("tau_a", "N.m").feedthrough(&INPUTS).describe("torque on side a = -tau"),
            VarSpec::output("tau_b", "N.m").feedthrough(&INPUTS).describe("torque on side b = +tau"),
            VarSpec::output("tau", "N.m")
                .feedthrough(&INPUTS)
                .describe("mesh torque, positive when a drives b forward"),
            VarSpec::output("delta", "rad").feedthrough(&ANGLES).describe("relative angle phi_a - phi_b"),
            VarSpec::output("contact", "")
                .integer()
                .range(-1.0, 1.0)
                .feedthrough(&ANGLES)
                .describe("+1: delta > alpha, -1: delta < -alpha, 0: inside the gap"),
        ],
    )
});

impl Block for Backlash {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.p = kernel::Params { alpha: v[Self::ALPHA], km: v[Self::KM], cm: v[Self::CM], pd: v[Self::PD] };
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.evaluate(t0, v)?;
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let delta = v[Self::PHI_A] - v[Self::PHI_B];
        let (tau, contact) = self.law(delta, v[Self::W_A] - v[Self::W_B]);
        v[Self::DELTA] = delta;
        v[Self::CONTACT] = f64::from(contact);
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
    use crate::mech::inertia::Inertia;
    use crate::mech::shaft::Shaft;
    use torsion_core::Instance;

    const ALPHA: f64 = 0.02;
    const KM: f64 = 1e4;
    const CM: f64 = 3.0;
    const PD: f64 = 1e-3;

    fn mesh(alpha: f64, km: f64, cm: f64, pd: f64) -> Instance {
        let mut m = Instance::new("mesh", Box::new(Backlash::new()));
        for (n, x) in [("alpha", alpha), ("Km", km), ("cm", cm), ("pd", pd)] {
            m.set(n, x).unwrap();
        }
        m.initialize(0.0).unwrap();
        m
    }

    /// (tau, tau_a, tau_b, delta, contact) at phi_a = δ, phi_b = 0, w_a = δ̇, w_b = 0.
    fn eval(m: &mut Instance, delta: f64, ddelta: f64) -> (f64, f64, f64, f64, f64) {
        // split δ over both sides to exercise the relative form
        for (n, x) in [("phi_a", 0.5 * delta), ("phi_b", -0.5 * delta), ("w_a", 0.5 * ddelta), ("w_b", -0.5 * ddelta)] {
            m.set(n, x).unwrap();
        }
        let g = |m: &mut Instance, n: &str| m.get(n).unwrap();
        (g(m, "tau"), g(m, "tau_a"), g(m, "tau_b"), g(m, "delta"), g(m, "contact"))
    }

    fn grid() -> Vec<(f64, f64)> {
        let deltas = [-0.1, -0.03, -0.0205, -ALPHA, -0.0199, -0.01, 0.0, 0.007, 0.0199, ALPHA, 0.02001, 0.0208, 0.05];
        let speeds = [-1e3, -20.0, -1.0, -1e-3, 0.0, 1e-3, 1.0, 20.0, 1e3];
        deltas.iter().flat_map(|&d| speeds.iter().map(move |&s| (d, s))).collect()
    }

    #[test]
    fn spec_is_valid_with_feedthrough() {
        assert_eq!(SPEC.validate(), Ok(()));
        for o in [Backlash::TAU_A, Backlash::TAU_B, Backlash::TAU] {
            assert_eq!(SPEC.vars[o].depends_on, vec![4, 5, 6, 7]);
        }
        assert_eq!(SPEC.vars[Backlash::DELTA].depends_on, vec![4, 6]);
        assert_eq!(SPEC.vars[Backlash::CONTACT].depends_on, vec![4, 6]);
        let mut m = Instance::new("m", Box::new(Backlash::new()));
        assert!(m.set("alpha", -1e-3).is_err() && m.set("Km", 0.0).is_err());
        assert!(m.set("cm", -1.0).is_err() && m.set("pd", 0.0).is_err());
    }

    #[test]
    fn zero_torque_everywhere_inside_the_gap() {
        let mut m = mesh(ALPHA, KM, CM, PD);
        for k in 0..=200 {
            let d = -ALPHA + 2.0 * ALPHA * k as f64 / 200.0;
            for s in [-1e4, -1.0, 0.0, 1.0, 1e4] {
                let (tau, ta, tb, delta, contact) = eval(&mut m, d, s);
                assert_eq!((tau, ta, tb, contact), (0.0, 0.0, 0.0, 0.0), "δ {d} δ̇ {s}");
                assert!((delta - d).abs() < 1e-17);
            }
        }
    }

    #[test]
    fn torque_is_continuous_at_contact_for_any_approach_speed() {
        let mut m = mesh(ALPHA, KM, CM, PD);
        for s in [1e-3, 1.0, 100.0, 1e5] {
            let mut last = f64::INFINITY;
            for k in 1..=12 {
                let p = (ALPHA + 10f64.powi(-k)) - ALPHA; // the penetration as the block computes it
                let (tau, ..) = eval(&mut m, ALPHA + 10f64.powi(-k), s);
                // bound of the module doc: |τ| ≤ (Km + cm |δ̇| / pd) p
                assert!(tau >= 0.0 && tau <= (KM + CM * s / PD) * p * (1.0 + 1e-9) + 1e-300, "s {s} p {p}: {tau}");
                assert!(tau <= last, "decreasing towards first touch");
                last = tau;
            }
            assert!(last < 1e-3 * (1.0 + s), "torque → 0 at p → 0: {last} at s {s}");
        }
        // beyond pd it is the plain spring–damper, and the ramp joins it continuously
        let (tau, ..) = eval(&mut m, ALPHA + 5e-3, 2.0);
        assert!((tau - (KM * 5e-3 + CM * 2.0)).abs() < 1e-9);
        let (below, ..) = eval(&mut m, ALPHA + PD * (1.0 - 1e-9), 2.0);
        let (above, ..) = eval(&mut m, ALPHA + PD * (1.0 + 1e-9), 2.0);
        assert!((below - above).abs() < 1e-6);
        let (at, ..) = eval(&mut m, ALPHA + 0.5 * PD, 2.0);
        assert!((at - (KM * 0.5 * PD + CM * 0.5 * 2.0)).abs() < 1e-9, "half ramp: {at}");
    }

    #[test]
    fn law_is_odd_and_action_equals_reaction() {
        let mut m = mesh(ALPHA, KM, CM, PD);
        for (d, s) in grid() {
            let (tau, ta, tb, delta, contact) = eval(&mut m, d, s);
            let (tau_n, _, _, delta_n, contact_n) = eval(&mut m, -d, -s);
            assert_eq!(tau_n, -tau, "τ(−δ, −δ̇) = −τ(δ, δ̇) at δ {d} δ̇ {s}");
            assert_eq!(contact_n, -contact);
            assert_eq!(delta_n, -delta);
            assert_eq!((ta, tb), (-tau, tau));
            let expected_contact = if d > ALPHA {
                1.0
            } else if d < -ALPHA {
                -1.0
            } else {
                0.0
            };
            assert_eq!(contact, expected_contact, "δ {d}");
        }
    }

    #[test]
    fn mesh_never_pulls_the_teeth_together() {
        let mut m = mesh(ALPHA, KM, CM, PD);
        for (d, s) in grid() {
            let (tau, _, _, _, contact) = eval(&mut m, d, s);
            assert!(tau * contact >= 0.0, "adhesive torque {tau} at δ {d} δ̇ {s}");
        }
        // fast separation: raw law Km p + cm δ̇ = 10 − 3000 < 0 ⇒ clipped to zero, contact still +1
        let (tau, _, _, _, contact) = eval(&mut m, ALPHA + 1e-3, -1e3);
        assert_eq!((tau, contact), (0.0, 1.0));
        let (tau, _, _, _, contact) = eval(&mut m, -ALPHA - 1e-3, 1e3);
        assert_eq!((tau, contact), (0.0, -1.0));
    }

    #[test]
    fn zero_gap_undamped_mesh_is_the_linear_shaft() {
        let mut m = mesh(0.0, 2.4504, 0.0, PD);
        let mut s = Instance::new("s", Box::new(Shaft::new()));
        s.set("Ks", 2.4504).unwrap();
        s.initialize(0.0).unwrap();
        for (d, sp) in grid() {
            let (tau, ..) = eval(&mut m, d, sp);
            for (n, x) in [("phi_a", 0.5 * d), ("phi_b", -0.5 * d), ("w_a", 0.5 * sp), ("w_b", -0.5 * sp)] {
                s.set(n, x).unwrap();
            }
            assert_eq!(tau, s.get("tau").unwrap());
        }
    }

    /// Body a (speed 1) hits body b (at rest) through the mesh; returns (restitution, momentum drift, ωm).
    fn impact(h: f64, cm: f64, pd: f64) -> (f64, f64, f64) {
        let (ja, jb) = (1e-2, 2e-2);
        let mut a = Instance::new("a", Box::new(Inertia::new()));
        a.set("J", ja).unwrap();
        a.set("w0", 1.0).unwrap();
        let mut b = Instance::new("b", Box::new(Inertia::new()));
        b.set("J", jb).unwrap();
        a.initialize(0.0).unwrap();
        b.initialize(0.0).unwrap();
        let mut m = mesh(ALPHA, KM, cm, pd);
        let m0 = ja * 1.0;
        let mut drift = 0.0f64;
        let mut touched = false;
        for _ in 0..(0.05 / h) as usize {
            for (src, dst) in [("phi", "phi_a"), ("w", "w_a")] {
                m.set(dst, a.get(src).unwrap()).unwrap();
            }
            for (src, dst) in [("phi", "phi_b"), ("w", "w_b")] {
                m.set(dst, b.get(src).unwrap()).unwrap();
            }
            let contact = m.get("contact").unwrap();
            touched |= contact != 0.0;
            if touched && contact == 0.0 {
                break;
            }
            a.set("tau1", m.get("tau_a").unwrap()).unwrap();
            b.set("tau1", m.get("tau_b").unwrap()).unwrap();
            for i in [&mut a, &mut b, &mut m] {
                i.step(h).unwrap();
            }
            drift = drift.max((ja * a.get("w").unwrap() + jb * b.get("w").unwrap() - m0).abs());
        }
        assert!(touched, "the bodies met");
        let rel_after = a.get("w").unwrap() - b.get("w").unwrap();
        (-rel_after / 1.0, drift, (KM * (1.0 / ja + 1.0 / jb)).sqrt())
    }

    #[test]
    fn undamped_impact_restitution_error_is_first_order() {
        // Module doc: e ≈ exp(π ωm h / 4) for an undamped mesh; momentum is conserved exactly.
        let h0 = 2e-5;
        let runs: Vec<_> = [h0, h0 / 2.0, h0 / 4.0].iter().map(|&h| impact(h, 0.0, PD)).collect();
        let wm = runs[0].2;
        for (k, (e, drift, _)) in runs.iter().enumerate() {
            let h = h0 / 2f64.powi(k as i32);
            let predicted = (std::f64::consts::PI * wm * h / 4.0).exp() - 1.0;
            assert!(*e > 1.0, "an undamped explicit impact gains energy: e = {e}");
            assert!(
                (e - 1.0) > 0.5 * predicted && (e - 1.0) < 1.5 * predicted,
                "h {h}: e-1 {} vs {predicted}",
                e - 1.0
            );
            assert!(*drift < 1e-15, "momentum drift {drift}");
        }
        let order = ((runs[0].0 - 1.0) / (runs[1].0 - 1.0)).log2();
        let order2 = ((runs[1].0 - 1.0) / (runs[2].0 - 1.0)).log2();
        assert!((0.8..1.2).contains(&order) && (0.8..1.2).contains(&order2), "orders {order} {order2}");
    }

    #[test]
    fn damped_impact_loses_energy_like_a_linear_spring_damper() {
        // ζ = cm (1/Ja + 1/Jb) / (2 ωm) = 0.2: linear-impact restitution exp(−ζπ/√(1−ζ²)) ≈ 0.53.
        // Peak penetration ≈ v/ωm = 8e-4 rad; with pd = 1e-5 rad the ramp is negligible. The clip
        // at the end of contact releases the teeth where the linear damper would pull them back, so
        // less energy is dissipated: e lies above the linear value, by less than 15 %.
        let wm = (KM * 150.0f64).sqrt();
        let zeta = 0.2;
        let cm = 2.0 * zeta * wm / 150.0;
        let (e, drift, _) = impact(5e-6, cm, 1e-5);
        let linear = (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
        assert!(e < 1.0 && e > linear && e < 1.15 * linear, "e {e} vs linear {linear}");
        assert!(drift < 1e-15);
    }
}
