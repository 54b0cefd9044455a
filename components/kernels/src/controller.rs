//! The sampled linear controllers (`IP`, `MIP`, `MIPD`, `PI2DoF`, `PID2DoF`): output limit,
//! anti-windup and the discrete state update shared by all kinds.
//!
//! A kind's continuous realization with inputs `[r, y, c]` (`c`: anti-windup correction of the
//! integrator input) is discretized by the std side (`torsion_blocks::control::engine`, step `Ts`,
//! the block's `method`) into [`Mats`]; at most [`NX`] states, state 0 the integral term. At
//! sample `k`, with `w = [r, y]`:
//!
//! ```text
//! u_unsat = Dd w + Cd xd                   (summed Dd0 r + Dd1 y, then + Cd_i xd_i)
//! u       = u_max if u_unsat > u_max; u_min if u_unsat < u_min; else u_unsat
//! at_limit = +1 / −1 / 0 accordingly;   i_term = xd0 + Q0 w
//! c       = 0 (aw none); −Ki e if clamping and the limit is hit in the direction of
//!           e (aw 1, `drive = B_int w`); Kaw (u − u_unsat) (aw 2)
//! xd      ← Bd [r, y, c] + Ad xd
//! ```
//!
//! [`hat`] and [`from_hat`] map the discrete state to and from the continuous coordinates
//! `x̂ = P xd + Q w` (initialization and bumpless retuning are defined on `x̂`);
//! [`ipd_initial_hat`] and [`pid2dof_initial_hat`] give `x̂(t0)` of each kind.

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
    /// Scheme of integer code 0, 1 or 2; `None` for any other value.
    pub fn from_aw(code: f64) -> Option<Self> {
        match code {
            0.0 => Some(AntiWindup::None),
            1.0 => Some(AntiWindup::Clamp),
            2.0 => Some(AntiWindup::BackCalculation),
            _ => None,
        }
    }
}

/// Output limit and anti-windup settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lower output limit (N·m).
    pub u_min: f64,
    /// Upper output limit (N·m).
    pub u_max: f64,
    /// Anti-windup scheme.
    pub aw: AntiWindup,
    /// Back-calculation gain, 1/s.
    pub kaw: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { u_min: f64::NEG_INFINITY, u_max: f64::INFINITY, aw: AntiWindup::None, kaw: 0.0 }
    }
}

/// Discrete matrices and continuous-coordinate maps, in fixed arrays.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Mats {
    /// Number of states in use (1 or 2; 0 before the first discretization).
    pub n: usize,
    /// `Ad`.
    pub ad: [[f64; NX]; NX],
    /// Columns `r`, `y`, `c`.
    pub bd: [[f64; 3]; NX],
    /// `Cd`.
    pub cd: [f64; NX],
    /// Columns `r`, `y` (the correction `c` never reaches the output directly).
    pub dd: [f64; 2],
    /// `P` of `x̂ = P xd + Q w`.
    pub p: [[f64; NX]; NX],
    /// `Q` of `x̂ = P xd + Q w`, columns `r`, `y`.
    pub q: [[f64; 2]; NX],
    /// `P⁻¹`.
    pub pinv: [[f64; NX]; NX],
    /// Continuous integrator input row `B[0]` for `r`, `y` (`[Ki, −Ki]`).
    pub b_int: [f64; 2],
}

/// Values computed at one sample instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Limited command `min(max(u_unsat, u_min), u_max)` (N·m).
    pub u: f64,
    /// Command before the limit (N·m).
    pub u_unsat: f64,
    /// `+1` above `u_max`, `−1` below `u_min`, else 0.
    pub at_limit: f64,
    /// Integral-term value `x̂₀` (N·m).
    pub i_term: f64,
}

/// Output, limited output, limit flag and integral term at the current instant (`w = [r, y]`).
#[inline]
pub fn sample(m: &Mats, lim: &Limits, x: &[f64; NX], w: [f64; 2]) -> Sample {
    match m.n {
        1 => sample_n::<1>(m, lim, x, w),
        2 => sample_n::<2>(m, lim, x, w),
        _ => sample_n::<0>(m, lim, x, w),
    }
}

/// [`sample`] for `N = m.n` states: the loops unroll; the operations and their order are those of
/// the general formula.
// the indexed loops are the formula `Σ_j a_ij x_j`, unrolled for the constant `N`
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn sample_n<const N: usize>(m: &Mats, lim: &Limits, x: &[f64; NX], w: [f64; 2]) -> Sample {
    let mut uu = m.dd[0] * w[0] + m.dd[1] * w[1];
    for i in 0..N {
        uu += m.cd[i] * x[i];
    }
    let (lo, hi) = (lim.u_min, lim.u_max);
    let (u, at_limit) = if uu > hi {
        (hi, 1.0)
    } else if uu < lo {
        (lo, -1.0)
    } else {
        (uu, 0.0)
    };
    let i_term = x[0] + m.q[0][0] * w[0] + m.q[0][1] * w[1];
    Sample { u, u_unsat: uu, at_limit, i_term }
}

/// Advance `t_k → t_{k+1}` with `w` held, deciding the anti-windup correction at `t_k`.
#[inline]
pub fn advance(m: &Mats, lim: &Limits, x: &mut [f64; NX], w: [f64; 2]) {
    match m.n {
        1 => advance_n::<1>(m, lim, x, w),
        2 => advance_n::<2>(m, lim, x, w),
        _ => advance_n::<0>(m, lim, x, w),
    }
}

#[inline(always)]
fn advance_n<const N: usize>(m: &Mats, lim: &Limits, x: &mut [f64; NX], w: [f64; 2]) {
    let s = sample_n::<N>(m, lim, x, w);
    update_n::<N>(m, lim, x, w, &s);
}

/// [`advance`] when the sample `s = sample(m, lim, x, w)` of this instant is already computed
/// (generated code: the outputs were just emitted from it); the same operations.
#[inline]
pub fn advance_sampled(m: &Mats, lim: &Limits, x: &mut [f64; NX], w: [f64; 2], s: &Sample) {
    match m.n {
        1 => update_n::<1>(m, lim, x, w, s),
        2 => update_n::<2>(m, lim, x, w, s),
        _ => update_n::<0>(m, lim, x, w, s),
    }
}

// the indexed loops are the formula `Σ_j a_ij x_j`, unrolled for the constant `N`
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn update_n<const N: usize>(m: &Mats, lim: &Limits, x: &mut [f64; NX], w: [f64; 2], s: &Sample) {
    let c = match lim.aw {
        AntiWindup::None => 0.0,
        AntiWindup::Clamp => {
            let drive = m.b_int[0] * w[0] + m.b_int[1] * w[1];
            if (s.at_limit > 0.0 && drive > 0.0) || (s.at_limit < 0.0 && drive < 0.0) {
                -drive
            } else {
                0.0
            }
        }
        AntiWindup::BackCalculation => lim.kaw * (s.u - s.u_unsat),
    };
    let mut xn = [0.0; NX];
    for (i, xni) in xn.iter_mut().enumerate().take(N) {
        let mut acc = m.bd[i][0] * w[0] + m.bd[i][1] * w[1] + m.bd[i][2] * c;
        for j in 0..N {
            acc += m.ad[i][j] * x[j];
        }
        *xni = acc;
    }
    *x = xn;
}

/// Continuous coordinates `x̂ = P xd + Q w`.
#[inline]
#[allow(clippy::needless_range_loop)]
pub fn hat(m: &Mats, x: &[f64; NX], w: [f64; 2]) -> [f64; NX] {
    let mut xh = [0.0; NX];
    for (i, xhi) in xh.iter_mut().enumerate().take(m.n) {
        let mut s = m.q[i][0] * w[0] + m.q[i][1] * w[1];
        for j in 0..m.n {
            s += m.p[i][j] * x[j];
        }
        *xhi = s;
    }
    xh
}

/// The discrete state of continuous coordinates `xh`: `xd = P⁻¹ (x̂ − Q w)`.
#[inline]
pub fn from_hat(m: &Mats, xh: [f64; NX], w: [f64; 2]) -> [f64; NX] {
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
    x
}

/// `x̂(t0)` of `IP` (`td = 0`), `MIP`, `MIPD`: integral term `i0`, the filter at rest for the
/// measurement `y` (`u_unsat(t0) = i0 − Kp y`).
#[inline]
pub fn ipd_initial_hat(kp: f64, kd: f64, td: f64, i0: f64, y: f64) -> [f64; NX] {
    if td == 0.0 {
        [i0, 0.0]
    } else {
        [i0, i0 - kp * y + kd / td * y]
    }
}

/// `x̂(t0)` of `PI2DoF` (`tau = 0`) and `PID2DoF`: integral term `i0`, the derivative filter at
/// rest for `[r, y]`.
#[inline]
pub fn pid2dof_initial_hat(tau: f64, wd: f64, i0: f64, r: f64, y: f64) -> [f64; NX] {
    [i0, if tau == 0.0 { 0.0 } else { wd * r - y }]
}
