//! The sampled linear controller engine shared by all controller kinds.
//!
//! A controller kind supplies its continuous realization with the input vector
//! `[r, y, c]` (reference, measurement, anti-windup correction of the integrator
//! input, see below) and one output, the unlimited command `u_unsat`:
//!
//! ```text
//! ẋ = A x + B [r, y, c]ᵀ,    u_unsat = C x + D [r, y, c]ᵀ,   x[0] = integral term (N·m)
//! ```
//!
//! State 0 is always the *integral-term value* `xi = ∫ (Ki (r − y) + c) dt`
//! (not `∫ e dt`), with row 0 of `A` zero: the integrator is fed by inputs only.
//! At most two states. The engine discretizes `(A, B, C, D)` with
//! [`crate::lti::StateSpace::discretize`] (step `Ts`, the block's `method`) and
//! keeps the discrete state `xd` of the causal form
//! `xd[k+1] = Ad xd[k] + Bd w[k]`, `u_unsat[k] = Cd xd[k] + Dd w[k]`.
//!
//! # Continuous coordinates
//! Each method's discrete state is a fixed affine image of its approximation
//! `x̂[k]` of the continuous state at `t_k` (see the `lti` module):
//!
//! ```text
//! x̂ = P xd + Q w,   w = [r, y]:
//!   ZOH, forward Euler:  P = I,  Q = 0
//!   Tustin:              P = M = (I − A Ts/2)⁻¹,  Q = M B Ts/2     (P⁻¹ = I − A Ts/2)
//!   backward Euler:      P = I,  Q = (I − A Ts)⁻¹ B Ts
//! ```
//!
//! so that `u_unsat = C x̂ + D w` for every method. Initialization and retuning
//! are defined on `x̂` (the same meaning for every method) and mapped back with
//! `xd = P⁻¹ (x̂ − Q w)`. Because row 0 of `A` is zero, row 0 of `Ad` is `e₀ᵀ` and
//! row 0 of `Bd` is `Ts·B[0]` for every method: the discrete integrator
//! accumulator advances by `Ts (Ki e[k] + c[k])` per step, and the integral term
//! seen at the output is `x̂₀ = xd₀ + Q₀ w` (the share of the current sample:
//! `Ki e Ts/2` for Tustin, `Ki e Ts` for backward Euler, none for ZOH/FE).
//!
//! # Output limit and anti-windup
//! `u = min(max(u_unsat, u_min), u_max)`, `at_limit = +1 / −1` when `u_unsat` is
//! strictly above `u_max` / below `u_min`, else 0. The anti-windup correction
//! `c[k]` is decided at `t_k` from `u_unsat[k]` and enters only the state update
//! of the step `t_k → t_{k+1}` (column `c` of `Bd`; the output at `t_k` has
//! already been emitted with `c = 0`):
//! - `aw = 0` none: `c = 0`;
//! - `aw = 1` conditional integration (clamping): `c = −Ki e[k]` (the integrator
//!   input is cancelled, so the accumulator is not advanced) in a step where
//!   `u_unsat > u_max` and `e > 0`, or `u_unsat < u_min` and `e < 0`; else `c = 0`;
//! - `aw = 2` back-calculation: `c = Kaw (u − u_unsat)`, `Kaw` in 1/s
//!   (`1/Kaw` is the tracking time constant); `0 < Kaw·Ts ≤ 1` is required so
//!   that the discrete correction of the accumulator does not overshoot.
//!
//! `e = r − y`; `Ki > 0`, so the sign of the integrator input is that of `e`.

use crate::lti::{Method, StateSpace};
use nalgebra::DMatrix;
use torsion_core::BlockError;

/// Largest number of controller states.
pub const NX: usize = 2;

/// Anti-windup scheme (block parameter `aw`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AntiWindup {
    /// `aw = 0`: the integrator runs freely.
    None,
    /// `aw = 1`: conditional integration (clamping).
    Clamp,
    /// `aw = 2`: back-calculation with gain `Kaw`.
    BackCalculation,
}

impl AntiWindup {
    /// Scheme from its integer code 0, 1 or 2.
    pub fn from_code(code: f64) -> Result<Self, BlockError> {
        match code {
            0.0 => Ok(AntiWindup::None),
            1.0 => Ok(AntiWindup::Clamp),
            2.0 => Ok(AntiWindup::BackCalculation),
            _ => Err(BlockError::out_of_range(
                "aw",
                code,
                "0 (none), 1 (conditional integration) or 2 (back-calculation)",
            )),
        }
    }
}

/// Output limit and anti-windup settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub u_min: f64,
    pub u_max: f64,
    pub aw: AntiWindup,
    /// Back-calculation gain, 1/s.
    pub kaw: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { u_min: f64::NEG_INFINITY, u_max: f64::INFINITY, aw: AntiWindup::None, kaw: 0.0 }
    }
}

impl Limits {
    /// Check `u_min ≤ u_max` and the back-calculation gain against `ts`.
    pub fn check(&self, ts: f64) -> Result<(), BlockError> {
        if self.u_min > self.u_max {
            return Err(BlockError::inconsistent(format!(
                "u_min = {} must not exceed u_max = {}",
                self.u_min, self.u_max
            )));
        }
        if self.aw == AntiWindup::BackCalculation && !(self.kaw > 0.0 && self.kaw * ts <= 1.0) {
            return Err(BlockError::out_of_range(
                "Kaw",
                self.kaw,
                format!("(0, 1/Ts] = (0, {}] 1/s for back-calculation (aw = 2)", 1.0 / ts),
            ));
        }
        Ok(())
    }
}

/// Discrete matrices and continuous-coordinate maps, in fixed arrays.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Mats {
    pub n: usize,
    pub ad: [[f64; NX]; NX],
    /// Columns `r`, `y`, `c`.
    pub bd: [[f64; 3]; NX],
    pub cd: [f64; NX],
    /// Columns `r`, `y` (the correction `c` never reaches the output directly).
    pub dd: [f64; 2],
    pub p: [[f64; NX]; NX],
    pub q: [[f64; 2]; NX],
    pub pinv: [[f64; NX]; NX],
    /// Continuous integrator input row `B[0]` for `r`, `y` (`[Ki, −Ki]`).
    pub b_int: [f64; 2],
}

impl Mats {
    /// Discretize `ss` (inputs `[r, y, c]`, one output, ≤ 2 states) with step `ts` by `method`.
    pub fn new(ss: &StateSpace, ts: f64, method: Method) -> Result<Self, BlockError> {
        let n = ss.states();
        if n == 0 || n > NX || ss.b.ncols() != 3 || ss.c.nrows() != 1 {
            return Err(BlockError::Other(format!(
                "controller realization must have 1..={NX} states, inputs [r, y, c] and one output"
            )));
        }
        let d = ss.discretize(ts, method)?;
        let eye = DMatrix::<f64>::identity(n, n);
        let wcols = ss.b.columns(0, 2).into_owned();
        let (p, q, pinv) = match method {
            Method::Zoh | Method::ForwardEuler => (eye.clone(), DMatrix::zeros(n, 2), eye.clone()),
            Method::Tustin => {
                let pinv = &eye - &ss.a * (ts / 2.0);
                let m = pinv.clone().try_inverse().ok_or_else(|| BlockError::Other("I - A Ts/2 is singular".into()))?;
                let q = &m * &wcols * (ts / 2.0);
                (m, q, pinv)
            }
            Method::BackwardEuler => {
                let m = (&eye - &ss.a * ts)
                    .try_inverse()
                    .ok_or_else(|| BlockError::Other("I - A Ts is singular".into()))?;
                (eye.clone(), &m * &wcols * ts, eye.clone())
            }
        };
        let mut out = Mats { n, ..Mats::default() };
        for i in 0..n {
            for j in 0..n {
                out.ad[i][j] = d.ad[(i, j)];
                out.p[i][j] = p[(i, j)];
                out.pinv[i][j] = pinv[(i, j)];
            }
            for j in 0..3 {
                out.bd[i][j] = d.bd[(i, j)];
            }
            for j in 0..2 {
                out.q[i][j] = q[(i, j)];
            }
            out.cd[i] = d.cd[(0, i)];
        }
        out.dd = [d.dd[(0, 0)], d.dd[(0, 1)]];
        out.b_int = [ss.b[(0, 0)], ss.b[(0, 1)]];
        Ok(out)
    }
}

/// The engine: matrices, discrete state, limits.
#[derive(Debug, Clone, Default)]
pub struct Engine {
    pub m: Mats,
    pub x: [f64; NX],
    pub lim: Limits,
    /// A state exists (initialized or restored): a reconfigure maps it.
    pub ready: bool,
}

/// Values computed at one sample instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub u: f64,
    pub u_unsat: f64,
    pub at_limit: f64,
    /// Integral-term value `x̂₀` (N·m).
    pub i_term: f64,
}

impl Engine {
    /// `u_unsat = Cd xd + Dd w`.
    #[inline]
    pub fn unsat(&self, w: [f64; 2]) -> f64 {
        let m = &self.m;
        let mut s = m.dd[0] * w[0] + m.dd[1] * w[1];
        for i in 0..m.n {
            s += m.cd[i] * self.x[i];
        }
        s
    }

    /// Output, limited output, limit flag and integral term at the current instant.
    #[inline]
    pub fn sample(&self, w: [f64; 2]) -> Sample {
        let uu = self.unsat(w);
        let (lo, hi) = (self.lim.u_min, self.lim.u_max);
        let (u, at_limit) = if uu > hi {
            (hi, 1.0)
        } else if uu < lo {
            (lo, -1.0)
        } else {
            (uu, 0.0)
        };
        let i_term = self.x[0] + self.m.q[0][0] * w[0] + self.m.q[0][1] * w[1];
        Sample { u, u_unsat: uu, at_limit, i_term }
    }

    /// Continuous coordinates `x̂ = P xd + Q w`.
    pub fn hat(&self, w: [f64; 2]) -> [f64; NX] {
        let m = &self.m;
        let mut xh = [0.0; NX];
        for (i, xhi) in xh.iter_mut().enumerate().take(m.n) {
            let mut s = m.q[i][0] * w[0] + m.q[i][1] * w[1];
            for j in 0..m.n {
                s += m.p[i][j] * self.x[j];
            }
            *xhi = s;
        }
        xh
    }

    /// Set the discrete state from continuous coordinates: `xd = P⁻¹ (x̂ − Q w)`.
    pub fn set_hat(&mut self, xh: [f64; NX], w: [f64; 2]) {
        let m = &self.m;
        let mut r = [0.0; NX];
        for i in 0..m.n {
            r[i] = xh[i] - m.q[i][0] * w[0] - m.q[i][1] * w[1];
        }
        let mut x = [0.0; NX];
        for (i, xi) in x.iter_mut().enumerate().take(m.n) {
            for (j, rj) in r.iter().enumerate().take(m.n) {
                *xi += m.pinv[i][j] * rj;
            }
        }
        self.x = x;
        self.ready = true;
    }

    /// Advance `t_k → t_{k+1}` with `w` held, deciding the anti-windup correction at `t_k`.
    #[inline]
    pub fn advance(&mut self, w: [f64; 2]) {
        let s = self.sample(w);
        let m = &self.m;
        let c = match self.lim.aw {
            AntiWindup::None => 0.0,
            AntiWindup::Clamp => {
                let drive = m.b_int[0] * w[0] + m.b_int[1] * w[1];
                if (s.at_limit > 0.0 && drive > 0.0) || (s.at_limit < 0.0 && drive < 0.0) {
                    -drive
                } else {
                    0.0
                }
            }
            AntiWindup::BackCalculation => self.lim.kaw * (s.u - s.u_unsat),
        };
        let mut xn = [0.0; NX];
        for (i, xni) in xn.iter_mut().enumerate().take(m.n) {
            let mut acc = m.bd[i][0] * w[0] + m.bd[i][1] * w[1] + m.bd[i][2] * c;
            for j in 0..m.n {
                acc += m.ad[i][j] * self.x[j];
            }
            *xni = acc;
        }
        self.x = xn;
    }
}

/// Check every parameter of `v` against its row of `spec` (the instance does
/// this too; blocks driven through the unchecked fast path still must not let
/// NaN or out-of-range values through).
pub fn check_params(spec: &torsion_core::BlockSpec, v: &[f64]) -> Result<(), BlockError> {
    for (var, &x) in spec.vars.iter().zip(v) {
        if var.causality == torsion_core::Causality::Parameter && !var.admits(x) {
            return Err(BlockError::out_of_range(&var.name, x, var.range_text()));
        }
    }
    Ok(())
}
