//! `Friction`: viscous + Coulomb + Stribeck friction, Karnopp stick–slip or `tanh` regularized.
//!
//! ```text
//! g(ω) = Fc + (Fs − Fc) exp(−(ω/ws)²)                                       Stribeck curve
//! Karnopp, |ω| < w_stick, |τd| ≤ Fs:  τ = clamp(−τd − Fs ω/w_stick, −Fs, Fs), stuck
//! Karnopp, |ω| < w_stick, |τd| > Fs:  τ = −sign(τd) g(ω) − bv ω               breakaway
//! Karnopp, |ω| ≥ w_stick:             τ = −sign(ω) g(ω) − bv ω
//! tanh:                               τ = −tanh(ω/eps) g(ω) − bv ω
//! ```
//!
//! `τd` is the sum of the other torques on the body. Memoryless.

use crate::Math;

/// Friction law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Model {
    /// Karnopp stick–slip.
    #[default]
    Karnopp,
    /// `tanh(ω/eps)` regularization, no stick state.
    Tanh,
}

/// Parameters.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Params {
    /// Viscous coefficient `bv` (N·m·s/rad).
    pub bv: f64,
    /// Coulomb level `Fc` (N·m).
    pub fc: f64,
    /// Static (breakaway) level `Fs` (N·m, ≥ `Fc`).
    pub fs: f64,
    /// Stribeck speed `ws` (rad/s, > 0).
    pub ws: f64,
    /// Half-width of the Karnopp stick band (rad/s, > 0).
    pub w_stick: f64,
    /// The law.
    pub model: Model,
    /// Smoothing speed of the `tanh` law (rad/s, > 0).
    pub eps: f64,
}

/// Stribeck curve `g(ω) = Fc + (Fs − Fc) exp(−(ω/ws)²)`.
#[inline]
pub fn stribeck<M: Math>(p: &Params, w: f64) -> f64 {
    let r = w / p.ws;
    p.fc + (p.fs - p.fc) * M::exp(-r * r)
}

/// Friction torque on the body and the stick flag, for speed `w` and other torques `tau_d`.
#[inline]
pub fn law<M: Math>(p: &Params, w: f64, tau_d: f64) -> (f64, bool) {
    match p.model {
        Model::Tanh => (-M::tanh(w / p.eps) * stribeck::<M>(p, w) - p.bv * w, false),
        Model::Karnopp if w.abs() < p.w_stick => {
            if tau_d.abs() <= p.fs {
                ((-tau_d - p.fs * w / p.w_stick).clamp(-p.fs, p.fs), true)
            } else {
                (-tau_d.signum() * stribeck::<M>(p, w) - p.bv * w, false)
            }
        }
        Model::Karnopp => (-w.signum() * stribeck::<M>(p, w) - p.bv * w, false),
    }
}
