//! `Shaft`: linear torsional spring–damper `τs = Ks (φa − φb) + b (ωa − ωb)` (001 eqs. 1–2);
//! side a receives `−τs`, side b `+τs`. Memoryless.

/// Parameters.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Params {
    /// Stiffness `Ks` (N·m/rad).
    pub ks: f64,
    /// Damping `b` (N·m·s/rad).
    pub b: f64,
}

/// Shaft torque `τs` (N·m) for the angles and speeds of the two sides.
#[inline]
pub fn torque(p: &Params, phi_a: f64, w_a: f64, phi_b: f64, w_b: f64) -> f64 {
    p.ks * (phi_a - phi_b) + p.b * (w_a - w_b)
}
