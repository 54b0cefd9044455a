//! Errors of the design math. Every variant carries the offending facts.

//!
//! A leaf of the crate's module graph: the only types it uses are the plain data of [`crate::types`].
//! Numbers in the messages go through [`torsion_core::Num`] (about 6 significant digits, `1e300`).

use crate::types::{Candidate, Controller, Gain};
use torsion_core::Num;

/// An error of the design math (normalization, closed loops, ratio assignment).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// The inertia ratio `q = Jm/(Jm+Jl)` (000 eq. 5) must lie in the open interval (0, 1) (000 eq. 12).
    #[error("inertia ratio q = {} is outside the open interval (0, 1) (000 eqs. 5, 12)", Num(*q))]
    QOutOfRange {
        /// The inertia ratio given.
        q: f64,
    },
    /// A quantity is NaN or infinite.
    #[error("{name} = {} is not finite", Num(*value))]
    NonFinite {
        /// Name of the quantity, e.g. `K_p*`.
        name: &'static str,
        /// Its value (NaN or ±inf).
        value: f64,
    },
    /// A quantity that must be strictly positive is not.
    #[error("{name} = {} is not allowed: must be > 0", Num(*value))]
    NonPositive {
        /// Name of the quantity, e.g. `T_d*`.
        name: &'static str,
        /// Its value (`≤ 0`).
        value: f64,
    },
    /// A gain was given (non-zero) or fixed that the controller type does not have.
    #[error("the {controller} controller has no gain {gain} (given {gain} = {}); its gains are {}", Num(*value), controller.gain_names())]
    GainNotInController {
        /// The controller kind.
        controller: Controller,
        /// The gain it does not have.
        gain: Gain,
        /// The value given or fixed for that gain.
        value: f64,
    },
    /// Characteristic-ratio assignment needs as many targets `γ_1..γ_k` as free gains, `k ≤ n − 1`.
    #[error("{controller}: {targets} ratio targets γ_1..γ_{targets} for {free} free gains; need equal counts and at most {max} targets (n − 1 for a degree-{} loop)", max + 1)]
    TargetCount {
        /// The controller kind.
        controller: Controller,
        /// Number of ratio targets given.
        targets: usize,
        /// Number of free (not fixed) gains.
        free: usize,
        /// Largest allowed number of targets, `n − 1` for the degree-`n` loop.
        max: usize,
    },
    /// A gain is fixed twice, or fixed as a ratio of a gain that is itself fixed by a ratio.
    #[error("gain {gain} is fixed twice, or fixed as a ratio of a gain that is itself ratio-fixed")]
    FixConflict {
        /// The gain fixed twice, or fixed as a ratio of a ratio-fixed gain.
        gain: Gain,
    },
    /// A characteristic ratio `γ_i = a_i²/(a_{i−1} a_{i+1})` (000 eq. 16) needs non-zero neighbours.
    #[error("characteristic ratio γ_{index} is undefined: coefficient a_{zero} = 0 (000 eq. 16)")]
    ZeroCoefficient {
        /// `i` of the undefined ratio `γ_i`.
        index: usize,
        /// Index of the zero coefficient (`i − 1` or `i + 1`).
        zero: usize,
    },
    /// The ratio-assignment equations reduce to an identically zero or rank-deficient system.
    #[error("degenerate ratio assignment: {reason}")]
    Degenerate {
        /// What degenerates, as a sentence.
        reason: String,
    },
    /// Ratio assignment found no admissible real solution (listing every real candidate and why it failed).
    #[error("no admissible {controller} design at q = {}: {} real candidate(s){}", Num(*q), candidates.len(), list(candidates))]
    NoAdmissibleSolution {
        /// The controller kind.
        controller: Controller,
        /// The inertia ratio `q`.
        q: f64,
        /// Every real solution, each with its rejection.
        candidates: Vec<Candidate>,
    },
    // ---- paper 001 and the transfer-function tools ----
    /// A scalar outside its allowed range (or not finite), with the range in words.
    #[error("{name} = {} is out of range: allowed {allowed}", Num(*value))]
    OutOfRange {
        /// Name of the scalar, e.g. `omega_star`.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// The allowed range in words.
        allowed: &'static str,
    },
    /// A transfer function whose numerator degree exceeds its denominator degree.
    #[error("transfer function is improper: numerator degree {num} > denominator degree {den} (allowed: num ≤ den)")]
    Improper {
        /// Numerator degree.
        num: usize,
        /// Denominator degree.
        den: usize,
    },
    /// A pole on or right of the imaginary axis where a stable transfer function is required.
    #[error("transfer function is not stable: pole {} {}i has Re ≥ 0 (allowed: all poles with Re < 0)", Num(*re), signed(*im))]
    Unstable {
        /// Real part of the offending pole (`≥ 0`).
        re: f64,
        /// Imaginary part of the offending pole.
        im: f64,
    },
    /// A polynomial or transfer function that cannot be used (zero, non-finite coefficients, …).
    #[error("invalid {what}: {why}")]
    Invalid {
        /// What was given, e.g. `polynomial for root finding`.
        what: &'static str,
        /// Why it cannot be used, with what is allowed.
        why: String,
    },
    /// A bounded iteration stopped at its cap without meeting its convergence test.
    #[error("{method} did not converge within {iterations} iterations: {detail}")]
    NotConverged {
        /// The iteration, e.g. `Aberth–Ehrlich polynomial root finding`.
        method: &'static str,
        /// Its iteration cap.
        iterations: usize,
        /// What did not converge, on which input.
        detail: String,
    },
    /// A design problem without a solution (singular equations, empty admissible range, …).
    #[error("no solution: {0}")]
    NoSolution(String),
}

impl DesignError {
    /// [`DesignError::OutOfRange`] for `name = value`, with the allowed range in words.
    pub fn out_of_range(name: &'static str, value: f64, allowed: &'static str) -> Self {
        DesignError::OutOfRange { name, value, allowed }
    }
}

/// `x` through [`Num`] with its sign always written (`+1.5`, `-2e-9`, `+0`), for `a ± bi`.
fn signed(x: f64) -> String {
    let s = Num(x).to_string();
    if s.starts_with('-') {
        s
    } else {
        format!("+{s}")
    }
}

fn list(c: &[Candidate]) -> String {
    c.iter().map(|c| format!("; {c}")).collect()
}

/// `Ok(x)` when `x` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, DesignError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(DesignError::NonFinite { name, value })
    }
}

/// `Ok(x)` when `x` is finite and `> 0`.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, DesignError> {
    if finite(name, value)? > 0.0 {
        Ok(value)
    } else {
        Err(DesignError::NonPositive { name, value })
    }
}
