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
//!
//! # Kernel
//! The per-sample arithmetic (output, limit, anti-windup, state update, coordinate maps) is the
//! `no_std` kernel [`torsion_kernels::controller`]; this module discretizes ([`discretize`]),
//! validates ([`check_limits`], [`anti_windup`]) and keeps the block's state.
//!
//! # The block
//! [`Controller`] is the one [`Block`] implementation of every controller kind;
//! a kind supplies a [`Law`] (its variable table, its gains, their continuous
//! realization and the two maps onto continuous coordinates). Evaluation:
//! `initialize(t0)` sets `x̂(t0)` by [`Law::initial_hat`] and writes the outputs;
//! `evaluate(t)` writes `u`, `u_unsat`, `at_limit` and the local `i_term = x̂₀`
//! from the state and the current `[r, y]` (idempotent); `do_step(t, Ts)` only
//! advances the state `t_k → t_{k+1}` with `[r, y]` held. Every output (and
//! `i_term`) depends on the current `r` and `y`, so none is state-only: the
//! caller evaluates at `t + Ts` once the new inputs are there (the master does at
//! every communication point where the instance is active, an
//! [`torsion_core::Instance`] right after its
//! `do_step` and again whenever an input changes). Until then the values in `v`
//! are those of the last evaluation.

use crate::lti::{Method, StateSpace};
use nalgebra::DMatrix;
use torsion_core::{check_sample_step, restore_into, Block, BlockError, BlockSpec, VarSpec};

use torsion_kernels::controller as kernel;
/// Largest number of controller states.
pub use torsion_kernels::controller::NX;
/// Anti-windup scheme (block parameter `aw`), output limit and anti-windup settings, the discrete
/// matrices and coordinate maps, and the values of one sample: the kernel's types.
pub use torsion_kernels::controller::{AntiWindup, Limits, Mats, Sample};

/// The anti-windup scheme of integer code 0, 1 or 2, or the error naming `aw` and the allowed codes.
pub fn anti_windup(code: f64) -> Result<AntiWindup, BlockError> {
    AntiWindup::from_aw(code).ok_or_else(|| {
        BlockError::out_of_range("aw", code, "0 (none), 1 (conditional integration) or 2 (back-calculation)")
    })
}

/// Check `u_min ≤ u_max` and the back-calculation gain against `ts`.
pub fn check_limits(lim: &Limits, ts: f64) -> Result<(), BlockError> {
    if lim.u_min > lim.u_max {
        return Err(BlockError::inconsistent(format!("u_min = {} must not exceed u_max = {}", lim.u_min, lim.u_max)));
    }
    if lim.aw == AntiWindup::BackCalculation && !(lim.kaw > 0.0 && lim.kaw * ts <= 1.0) {
        return Err(BlockError::out_of_range(
            "Kaw",
            lim.kaw,
            format!("(0, 1/Ts] = (0, {}] 1/s for back-calculation (aw = 2)", 1.0 / ts),
        ));
    }
    Ok(())
}

/// Largest eigenvalue magnitude of a 1×1 or 2×2 matrix (NaN if not finite).
fn spectral_radius(a: &DMatrix<f64>) -> f64 {
    match a.nrows() {
        1 => a[(0, 0)].abs(),
        2 => {
            let (tr, det) = (a[(0, 0)] + a[(1, 1)], a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)]);
            let disc = tr * tr / 4.0 - det;
            if disc >= 0.0 {
                (tr / 2.0).abs() + disc.sqrt()
            } else {
                det.abs().sqrt()
            }
        }
        _ => f64::NAN,
    }
}

/// The kernel's [`Mats`] of `ss` (inputs `[r, y, c]`, one output, ≤ 2 states) discretized with
/// step `ts` by `method`, with the continuous-coordinate maps of the module doc.
pub fn discretize(ss: &StateSpace, ts: f64, method: Method) -> Result<Mats, BlockError> {
    let n = ss.states();
    if n == 0 || n > NX || ss.b.ncols() != 3 || ss.c.nrows() != 1 {
        return Err(BlockError::Other(format!(
            "controller realization must have 1..={NX} states, inputs [r, y, c] and one output"
        )));
    }
    let d = ss.discretize(ts, method)?;
    let radius = spectral_radius(&d.ad);
    if radius.is_nan() || radius > 1.0 + 1e-9 {
        return Err(BlockError::Other(format!(
            "the {method:?} discretization with Ts = {} s has a discrete pole of magnitude {} > 1: the controller itself would diverge; use a smaller Ts or method 0 (Tustin), 1 (backward Euler) or 3 (ZOH)",
            torsion_core::fmt_num(ts),
            torsion_core::fmt_num(radius)
        )));
    }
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
            let m =
                (&eye - &ss.a * ts).try_inverse().ok_or_else(|| BlockError::Other("I - A Ts is singular".into()))?;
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

/// The engine: matrices, discrete state, limits.
#[derive(Debug, Clone, Default)]
pub struct Engine {
    /// Discrete matrices and coordinate maps.
    pub m: Mats,
    /// Discrete state `xd` (entries beyond `m.n` unused).
    pub x: [f64; NX],
    /// Output limit and anti-windup.
    pub lim: Limits,
    /// A state exists (initialized or restored): a reconfigure maps it.
    pub ready: bool,
}

impl Engine {
    /// `u_unsat = Cd xd + Dd w`.
    #[inline]
    pub fn unsat(&self, w: [f64; 2]) -> f64 {
        self.sample(w).u_unsat
    }

    /// Output, limited output, limit flag and integral term at the current instant.
    #[inline]
    pub fn sample(&self, w: [f64; 2]) -> Sample {
        kernel::sample(&self.m, &self.lim, &self.x, w)
    }

    /// Continuous coordinates `x̂ = P xd + Q w`.
    pub fn hat(&self, w: [f64; 2]) -> [f64; NX] {
        kernel::hat(&self.m, &self.x, w)
    }

    /// Set the discrete state from continuous coordinates: `xd = P⁻¹ (x̂ − Q w)`.
    pub fn set_hat(&mut self, xh: [f64; NX], w: [f64; 2]) {
        self.x = kernel::from_hat(&self.m, xh, w);
        self.ready = true;
    }

    /// Advance `t_k → t_{k+1}` with `w` held, deciding the anti-windup correction at `t_k`.
    #[inline]
    pub fn advance(&mut self, w: [f64; 2]) {
        kernel::advance(&self.m, &self.lim, &mut self.x, w);
    }
}

/// Value-reference offsets from [`Law::U_MIN`] of the variables every controller
/// kind has, in this order (`Ts` and `method` are value references 0 and 1).
pub mod slot {
    value_refs! {
        /// Offset of `u_min`: lower output limit (tunable, N·m).
        U_MIN = 0 => "u_min",
        /// Offset of `u_max`: upper output limit (tunable, N·m).
        U_MAX = 1 => "u_max",
        /// Offset of `aw`: anti-windup scheme code ([`AntiWindup`](super::AntiWindup)).
        AW = 2 => "aw",
        /// Offset of `Kaw`: back-calculation gain (tunable, 1/s).
        KAW = 3 => "Kaw",
        /// Offset of `i0`: integral term at `t0` (N·m).
        I0 = 4 => "i0",
        /// Offset of input `r`: reference speed (rad/s).
        R = 5 => "r",
        /// Offset of input `y`: measured motor speed (rad/s).
        Y = 6 => "y",
        /// Offset of output `u`: limited torque command (N·m).
        U = 7 => "u",
        /// Offset of output `u_unsat`: torque command before the limit (N·m).
        U_UNSAT = 8 => "u_unsat",
        /// Offset of output `at_limit`: `+1` above `u_max`, `−1` below `u_min`, else 0.
        AT_LIMIT = 9 => "at_limit",
        /// Offset of local `i_term`: integral-term value `x̂₀` (N·m).
        I_TERM = 10 => "i_term",
    }
}

/// What a controller kind supplies to [`Controller`].
pub trait Law: Copy + Eq + std::fmt::Debug + Send + 'static {
    /// Physical gains.
    type Gains: Copy + PartialEq + std::fmt::Debug + Send;
    /// Value reference of `u_min`; the rest of [`slot`] follows.
    const U_MIN: usize;
    /// The variable table of this kind.
    fn spec(self) -> &'static BlockSpec;
    /// The gains in `v` (checked by [`check_params`] before).
    fn gains(self, v: &[f64]) -> Self::Gains;
    /// Continuous realization with inputs `[r, y, c]` and output `u_unsat`.
    fn realization(g: &Self::Gains) -> Result<StateSpace, BlockError>;
    /// Continuous state `x̂(t0)` for the initial integral term `i0` and inputs `w = [r, y]`.
    fn initial_hat(g: &Self::Gains, i0: f64, w: [f64; 2]) -> [f64; NX];
    /// Bumpless retune: `x̂` under the gains `new` with the same `u_unsat` as `x̂` under `old`.
    fn map_hat(old: &Self::Gains, new: &Self::Gains, xh: [f64; NX], w: [f64; 2]) -> [f64; NX];
}

/// The realization `ss` with inputs `[r, y, c]` restricted to the inputs `[r, y]` (no anti-windup correction).
pub fn without_correction(ss: StateSpace) -> Result<StateSpace, BlockError> {
    StateSpace::new(ss.a, ss.b.columns(0, 2).into_owned(), ss.c, ss.d.columns(0, 2).into_owned())
}

/// The variable table of a controller kind: `Ts`, `method` (value references 0 and 1), the kind's
/// `gains` rows, the rows of [`slot`] (`u_min` … `i_term`, so [`Law::U_MIN`] is `2 + gains.len()`),
/// then the kind's `extra` rows.
pub fn controller_vars(gains: Vec<VarSpec>, extra: Vec<VarSpec>) -> Vec<VarSpec> {
    let u_min = 2 + gains.len();
    let ft = [u_min + slot::R, u_min + slot::Y];
    let mut vars = vec![
        VarSpec::param("Ts", "s", 1e-3).positive().describe("sample time"),
        VarSpec::param("method", "1", 0.0)
            .integer()
            .range(0.0, 3.0)
            .describe("discretization: 0 Tustin, 1 backward Euler, 2 forward Euler, 3 zero-order hold"),
    ];
    vars.extend(gains);
    vars.extend([
        VarSpec::tunable("u_min", "N.m", -1e9).describe("lower output limit"),
        VarSpec::tunable("u_max", "N.m", 1e9).describe("upper output limit"),
        VarSpec::param("aw", "1", 1.0)
            .integer()
            .range(0.0, 2.0)
            .describe("anti-windup: 0 none, 1 conditional integration (clamping), 2 back-calculation"),
        VarSpec::tunable("Kaw", "1/s", 0.0).non_negative().describe("back-calculation gain (aw = 2), 0 < Kaw Ts <= 1"),
        VarSpec::param("i0", "N.m", 0.0).describe("initial value of the integral term"),
        VarSpec::input("r", "rad/s", 0.0).describe("reference speed"),
        VarSpec::input("y", "rad/s", 0.0).no_start().describe("measured motor speed"),
        VarSpec::output("u", "N.m").discrete().feedthrough(&ft).describe("torque command, limited"),
        VarSpec::output("u_unsat", "N.m").discrete().feedthrough(&ft).describe("torque command before the limit"),
        VarSpec::output("at_limit", "1")
            .integer()
            .range(-1.0, 1.0)
            .discrete()
            .feedthrough(&ft)
            .describe("+1 above u_max, -1 below u_min, 0 inside"),
        VarSpec::local("i_term", "N.m").discrete().describe("integral-term value Ki * integral of (r - y)"),
    ]);
    vars.extend(extra);
    vars
}

/// A sampled controller block of kind `K` (see the module doc, "The block").
#[derive(Debug, Clone)]
pub struct Controller<K: Law> {
    kind: K,
    gains: K::Gains,
    ts: f64,
    method: Method,
    eng: Engine,
}

impl<K: Law> Controller<K> {
    /// Unconfigured block of `kind`; `gains` only until the first `configure`.
    pub(crate) fn with(kind: K, gains: K::Gains) -> Self {
        Controller { kind, gains, ts: 1e-3, method: Method::Tustin, eng: Engine::default() }
    }
    /// The controller kind.
    pub fn kind(&self) -> K {
        self.kind
    }
    /// Gains in force (after `configure`).
    pub fn gains(&self) -> K::Gains {
        self.gains
    }
    /// Discrete matrices in force (after `configure`).
    pub fn mats(&self) -> &Mats {
        &self.eng.m
    }
    /// Output limit and anti-windup in force (after `configure`).
    pub fn limits(&self) -> &Limits {
        &self.eng.lim
    }
    /// Discretization method in force (after `configure`).
    pub fn method(&self) -> Method {
        self.method
    }
    #[inline(always)]
    fn w(v: &[f64]) -> [f64; 2] {
        [v[K::U_MIN + slot::R], v[K::U_MIN + slot::Y]]
    }
}

impl<K: Law> Block for Controller<K> {
    fn spec(&self) -> &BlockSpec {
        self.kind.spec()
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        check_params(self.spec(), v)?;
        let ts = v[0];
        let method = Method::from_code(v[1])?;
        let at = |s: usize| v[K::U_MIN + s];
        let lim = Limits {
            u_min: at(slot::U_MIN),
            u_max: at(slot::U_MAX),
            aw: anti_windup(at(slot::AW))?,
            kaw: at(slot::KAW),
        };
        check_limits(&lim, ts)?;
        let gains = self.kind.gains(v);
        let mats = discretize(&K::realization(&gains)?, ts, method)?;
        if self.eng.ready {
            let w = Self::w(v);
            let xh = K::map_hat(&self.gains, &gains, self.eng.hat(w), w);
            self.eng.m = mats;
            self.eng.set_hat(xh, w);
        } else {
            self.eng.m = mats;
        }
        self.eng.lim = lim;
        (self.gains, self.ts, self.method) = (gains, ts, method);
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let w = Self::w(v);
        self.eng.set_hat(K::initial_hat(&self.gains, v[K::U_MIN + slot::I0], w), w);
        self.evaluate(t0, v)?;
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let s = self.eng.sample(Self::w(v));
        let o = &mut v[K::U_MIN + slot::U..=K::U_MIN + slot::I_TERM];
        o.copy_from_slice(&[s.u, s.u_unsat, s.at_limit, s.i_term]);
        Ok(())
    }
    /// Advance the state only; every output depends on `r`, `y` (see the module doc).
    fn do_step(&mut self, _t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        check_sample_step(h, self.ts)?;
        self.eng.advance(Self::w(v));
        Ok(())
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.ts)
    }
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        out.extend_from_slice(&self.eng.x[..self.eng.m.n]);
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        let mut x = [0.0; NX];
        restore_into(&mut x[..self.eng.m.n], s)?;
        self.eng.x = x;
        self.eng.ready = true;
        Ok(())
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
