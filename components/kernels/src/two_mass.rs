//! `TwoMass`: the two-mass plant of 001 eqs. 1–2 (motor and load inertia, compliant damped shaft,
//! viscous friction to ground), exactly discretized by zero-order hold.
//!
//! State `x = [φm, θ, ωm, ωl]` with the shaft twist `θ = φm − φl`; one step with the torques
//! `τm`, `τl` held is `x ← Φ x + Γ [τm, τl]` ([`crate::zoh::Zoh`]). Outputs (functions of the state only):
//!
//! ```text
//! φm = x0,  φl = x0 − x1,  ωm = x2,  ωl = x3,  τs = Ks θ + b (ωm − ωl)
//! ```
//!
//! Units SI (rad, rad/s, N·m); signs as `torsion_blocks::plant::two_mass`.

use crate::zoh::Zoh;

/// Parameters: the ZOH matrices for the step in use and the shaft coefficients of `τs`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Params {
    /// `Φ`, `Γ` of the continuous model for the step `h` (inputs `[τm, τl]`).
    pub zoh: Zoh<4>,
    /// Shaft stiffness `Ks` (N·m/rad).
    pub ks: f64,
    /// Shaft damping `b` (N·m·s/rad).
    pub b: f64,
}

/// State `[φm, θ = φm − φl, ωm, ωl]`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct State {
    /// `[φm, θ, ωm, ωl]` (rad, rad, rad/s, rad/s).
    pub x: [f64; 4],
}

/// Outputs at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// Motor speed ωm (rad/s).
    pub w_m: f64,
    /// Load speed ωl (rad/s).
    pub w_l: f64,
    /// Motor angle φm (rad).
    pub phi_m: f64,
    /// Load angle φl (rad).
    pub phi_l: f64,
    /// Shaft torque τs (N·m).
    pub tau_s: f64,
}

impl State {
    /// The state for initial angles and speeds.
    #[inline]
    pub fn new(phi_m0: f64, w_m0: f64, phi_l0: f64, w_l0: f64) -> Self {
        State { x: [phi_m0, phi_m0 - phi_l0, w_m0, w_l0] }
    }
}

/// One step `t → t + h` with `τm`, `τl` held.
#[inline]
pub fn step(p: &Params, s: &mut State, tau_m: f64, tau_l: f64) {
    p.zoh.advance(&mut s.x, [tau_m, tau_l]);
}

/// The outputs of state `s`.
#[inline]
pub fn output(p: &Params, s: &State) -> Output {
    let [phi_m, theta, w_m, w_l] = s.x;
    Output { w_m, w_l, phi_m, phi_l: phi_m - theta, tau_s: p.ks * theta + p.b * (w_m - w_l) }
}
