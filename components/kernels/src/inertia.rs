//! `Inertia`: rigid body `J ω̇ = τ − b ω`, `φ̇ = ω`, solved exactly for a torque held over the step.
//!
//! With `f = (τ − b ω(t))/J` and `x = b h/J`:
//!
//! ```text
//! ω(t+h) = ω + f h E1(x),             E1(x) = (1 − e^(−x))/x         (E1(0) = 1)
//! φ(t+h) = φ + ω h + f h² E2(x),      E2(x) = (x − 1 + e^(−x))/x²    (E2(0) = 1/2)
//! ```
//!
//! `E1` by `exp_m1`, `E2` by a 10-term Taylor series below `x = 0.1` (no cancellation).

use crate::Math;

/// Parameters.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Params {
    /// Moment of inertia `J` (kg·m², > 0).
    pub j: f64,
    /// Viscous friction to ground `b` (N·m·s/rad, ≥ 0).
    pub b: f64,
}

/// State `[φ, ω]` (rad, rad/s).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct State {
    /// `[φ, ω]`.
    pub x: [f64; 2],
}

/// `E1(x) = (1 − e^(−x))/x`, `E2(x) = (x − 1 + e^(−x))/x²` for `x ≥ 0`, accurate to rounding.
#[inline]
pub fn phi_functions<M: Math>(x: f64) -> (f64, f64) {
    if x < 0.1 {
        // E1 = Σ (−x)^n/(n+1)!, E2 = Σ (−x)^n/(n+2)!; 10 terms: truncation < 1e-17 at x = 0.1.
        let (mut e1, mut e2) = (0.0, 0.0);
        for n in (0..10).rev() {
            e1 = 1.0 / factorial(n + 1) - x * e1;
            e2 = 1.0 / factorial(n + 2) - x * e2;
        }
        (e1, e2)
    } else {
        let e1 = -M::exp_m1(-x) / x;
        (e1, (1.0 - e1) / x)
    }
}

#[inline]
fn factorial(n: u32) -> f64 {
    (1..=n).map(f64::from).product()
}

/// Acceleration `(τ − b ω)/J` at the current instant (`τ`: the summed torque, N·m).
#[inline]
pub fn acceleration(p: &Params, s: &State, tau: f64) -> f64 {
    (tau - p.b * s.x[1]) / p.j
}

/// The state at `t + h` for the torque `tau` held over `[t, t + h]` (the caller commits it after
/// checking it is finite).
#[inline]
pub fn next<M: Math>(p: &Params, s: &State, tau: f64, h: f64) -> State {
    let [phi, w] = s.x;
    let f = (tau - p.b * w) / p.j;
    let (e1, e2) = phi_functions::<M>(p.b * h / p.j);
    State { x: [phi + w * h + f * h * h * e2, w + f * h * e1] }
}
