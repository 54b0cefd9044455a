//! `Backlash`: gear mesh with half-gap `α` and a compliant, damped, non-adhesive contact.
//!
//! ```text
//! p = δ − α if δ > α;  δ + α if δ < −α;  0 otherwise        penetration
//! r = min(|p| / pd, 1),  τr = Km p + cm r δ̇                  damping ramp, raw law
//! τs = max(τr, 0) if p > 0;  min(τr, 0) if p < 0             non-adhesive clip
//! ```
//!
//! `δ = φa − φb`, `δ̇ = ωa − ωb`; side a receives `−τs`, side b `+τs`. Memoryless.

/// Parameters.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Params {
    /// Half-gap `α` (rad, ≥ 0).
    pub alpha: f64,
    /// Mesh stiffness `Km` (N·m/rad).
    pub km: f64,
    /// Mesh damping when fully engaged `cm` (N·m·s/rad).
    pub cm: f64,
    /// Penetration over which the damping ramps in `pd` (rad, > 0).
    pub pd: f64,
}

/// Contact torque `τs` and contact flag (`+1` for `δ > α`, `−1` for `δ < −α`, else 0) for the
/// relative angle `delta` and speed `ddelta`.
#[inline]
pub fn law(p: &Params, delta: f64, ddelta: f64) -> (f64, i8) {
    let (pen, contact) = if delta > p.alpha {
        (delta - p.alpha, 1)
    } else if delta < -p.alpha {
        (delta + p.alpha, -1)
    } else {
        return (0.0, 0);
    };
    let r = (pen.abs() / p.pd).min(1.0);
    let raw = p.km * pen + p.cm * r * ddelta;
    let tau = if pen > 0.0 { raw.max(0.0) } else { raw.min(0.0) };
    (tau, contact)
}
