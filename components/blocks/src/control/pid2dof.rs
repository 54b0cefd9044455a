//! 2DoF PI and PID speed controllers of 001 (eqs. 12 and 25), sampled at `Ts`.
//!
//! ```text
//! u_unsat = Kp (wp r − y) + (Ki/s)(r − y) + Kd s/(τ s + 1) · (wd r − y)     [N·m]
//! u       = min(max(u_unsat, u_min), u_max)
//! ```
//!
//! `wp, wd ∈ [0, 1]` are the setpoint weights of the proportional and derivative
//! parts (001 eq. 12: `wp = 1` 1DoF PI, `wp = 0` proportional feedback of the
//! output only), `τ > 0` the derivative filter time constant. `PI2DoF` is the
//! kind without derivative part (`Kd`, `tau`, `wd` absent). `Kd` may be negative
//! (001 Sec. 3: `Kd < 0` for poorly controllable systems with low `r`).
//!
//! Continuous realization, inputs `[r, y, c]` (`c`: anti-windup correction of the
//! integrator input, see [`super::engine`]):
//!
//! ```text
//! ẋi = Ki (r − y) + c                       (integral-term value, N·m)
//! ẋd = (wd r − y − xd)/τ                    (low-passed derivative input, rad/s; PID only)
//! u_unsat = Kp (wp r − y) + xi + (Kd/τ)(wd r − y − xd)
//! ```
//!
//! so the derivative term is `Kd·g` with the filtered derivative
//! `g = (wd r − y − xd)/τ` [rad/s²]. Discretization by `method` (0 Tustin,
//! 1 backward Euler, 2 forward Euler, 3 ZOH) with step `Ts`; the derivative
//! filter pole `−1/τ` maps like the m-IP filter pole (forward Euler unstable for
//! `τ < Ts/2`).
//!
//! Semantics: sampled block; `u`, `u_unsat`, `at_limit` have direct feedthrough
//! from `r` and `y`; `do_step` advances the state only, the outputs at `t + Ts`
//! are written by `evaluate` (see [`super::engine`], "The block"). `initialize` sets the integral term to `i0` and the
//! derivative filter at rest (`xd = wd r − y`, `g = 0`). Retuning is bumpless:
//! `u_unsat` does not change at the retune instant. The filtered derivative `g`
//! is kept, and the integral term absorbs the change of the proportional and
//! derivative terms on the current signals, `Δxi = −Δ(Kp wp)·r + ΔKp·y − ΔKd·g`
//! (zero for `Ki`, `tau`, `wd`); `i_term` is therefore the integrator state, equal
//! to `Ki ∫e` only up to such shifts.
//!
//! Variables: `Ts` \[s\], `method`, `Kp` [N·m·s/rad], `Ki` [N·m/rad], `wp` \[1\],
//! `u_min`, `u_max` [N·m], `aw`, `Kaw` [1/s], `i0` [N·m]; inputs `r`, `y` [rad/s];
//! outputs `u`, `u_unsat` [N·m], `at_limit`; local `i_term` [N·m]; PID2DoF also
//! `Kd` [N·m·s²/rad], `tau` \[s\], `wd` \[1\].

use super::engine::{controller_vars, without_correction, Controller, Law, NX};
use crate::lti::StateSpace;
use nalgebra::DMatrix;
use std::sync::LazyLock;
use torsion_core::{BlockError, BlockSpec, VarSpec};

/// PI (001 eq. 12) or PID (001 eq. 25).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pid2DofKind {
    /// 2DoF PI (001 eq. 12), block kind `PI2DoF`.
    Pi,
    /// 2DoF PID with filtered derivative (001 eq. 25), block kind `PID2DoF`.
    Pid,
}

impl Pid2DofKind {
    /// The block kind: `"PI2DoF"` or `"PID2DoF"`.
    pub fn name(self) -> &'static str {
        match self {
            Pid2DofKind::Pi => "PI2DoF",
            Pid2DofKind::Pid => "PID2DoF",
        }
    }
}

/// Physical gains; `tau = 0` (then `kd = 0`) is the PI controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid2DofGains {
    /// N·m·s/rad.
    pub kp: f64,
    /// N·m/rad.
    pub ki: f64,
    /// Setpoint weight of the proportional part, in `[0, 1]`.
    pub wp: f64,
    /// N·m·s²/rad.
    pub kd: f64,
    /// s; 0 = no derivative part.
    pub tau: f64,
    /// Setpoint weight of the derivative part, in `[0, 1]`.
    pub wd: f64,
}

impl Pid2DofGains {
    fn check(&self) -> Result<(), BlockError> {
        let g = self;
        let finite = [g.kp, g.ki, g.wp, g.kd, g.tau, g.wd].iter().all(|x| x.is_finite());
        if !finite || g.tau < 0.0 || (g.tau == 0.0 && g.kd != 0.0) {
            return Err(BlockError::inconsistent(format!(
                "PI/PID 2DoF gains must be finite with tau >= 0, and Kd = 0 when tau = 0 (got {g:?})"
            )));
        }
        Ok(())
    }

    /// Continuous realization with inputs `[r, y]` and output `u_unsat`.
    pub fn state_space(&self) -> Result<StateSpace, BlockError> {
        without_correction(self.state_space_aw()?)
    }

    /// Continuous realization with inputs `[r, y, c]` (`c` adds to the integrator input).
    pub fn state_space_aw(&self) -> Result<StateSpace, BlockError> {
        self.check()?;
        let Pid2DofGains { kp, ki, wp, kd, tau, wd } = *self;
        if tau == 0.0 {
            StateSpace::new(
                DMatrix::from_element(1, 1, 0.0),
                DMatrix::from_row_slice(1, 3, &[ki, -ki, 1.0]),
                DMatrix::from_element(1, 1, 1.0),
                DMatrix::from_row_slice(1, 3, &[kp * wp, -kp, 0.0]),
            )
        } else {
            StateSpace::new(
                DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -1.0 / tau]),
                DMatrix::from_row_slice(2, 3, &[ki, -ki, 1.0, wd / tau, -1.0 / tau, 0.0]),
                DMatrix::from_row_slice(1, 2, &[1.0, -kd / tau]),
                DMatrix::from_row_slice(1, 3, &[kp * wp + kd * wd / tau, -kp - kd / tau, 0.0]),
            )
        }
    }
}

/// 2DoF PI / PID controller block: the shared [`Controller`] with the law of this module.
pub type Pid2Dof = Controller<Pid2DofKind>;

impl Controller<Pid2DofKind> {
    value_refs! {
        /// Parameter `Ts`: sample time (s, > 0); `do_step` requires `h = Ts`.
        TS = 0 => "Ts",
        /// Parameter `method` (integer): discretization, 0 Tustin, 1 backward Euler, 2 forward Euler, 3 ZOH.
        METHOD = 1 => "method",
        /// Parameter `Kp` (tunable): proportional gain (N·m·s/rad, ≥ 0).
        KP = 2 => "Kp",
        /// Parameter `Ki` (tunable): integral gain on the error `r − y` (N·m/rad, > 0).
        KI = 3 => "Ki",
        /// Parameter `wp` (tunable): setpoint weight of the proportional part, in `[0, 1]`.
        WP = 4 => "wp",
        /// Parameter `u_min` (tunable): lower output limit (N·m).
        U_MIN = 5 => "u_min",
        /// Parameter `u_max` (tunable): upper output limit (N·m, ≥ `u_min`).
        U_MAX = 6 => "u_max",
        /// Parameter `aw` (integer): anti-windup, 0 none, 1 conditional integration, 2 back-calculation.
        AW = 7 => "aw",
        /// Parameter `Kaw` (tunable): back-calculation gain (1/s, `0 < Kaw Ts ≤ 1` when `aw = 2`).
        KAW = 8 => "Kaw",
        /// Parameter `i0`: integral term at `t0` (N·m).
        I0 = 9 => "i0",
        /// Input `r`: reference speed (rad/s).
        R = 10 => "r",
        /// Input `y`: measured motor speed (rad/s); must be connected.
        Y = 11 => "y",
        /// Output `u`: torque command limited to `[u_min, u_max]` (N·m).
        U = 12 => "u",
        /// Output `u_unsat`: torque command before the limit (N·m).
        U_UNSAT = 13 => "u_unsat",
        /// Output `at_limit` (integer): `+1` when `u_unsat > u_max`, `−1` when `u_unsat < u_min`, else 0.
        AT_LIMIT = 14 => "at_limit",
        /// Local `i_term`: integral-term value, the integrator state `x̂₀` (N·m).
        I_TERM = 15 => "i_term",
        /// Parameter `Kd` (tunable): derivative gain (N·m·s²/rad, either sign). PID2DoF only.
        KD = 16 => "Kd",
        /// Parameter `tau` (tunable): derivative filter time constant (s, > 0). PID2DoF only.
        TAU = 17 => "tau",
        /// Parameter `wd` (tunable): setpoint weight of the derivative part, in `[0, 1]`. PID2DoF only.
        WD = 18 => "wd",
    }

    /// An unconfigured controller of `kind`; its gains are read from the value vector at `configure`.
    pub fn new(kind: Pid2DofKind) -> Self {
        Controller::with(kind, Pid2DofGains { kp: 0.0, ki: 0.0, wp: 1.0, kd: 0.0, tau: 0.0, wd: 0.0 })
    }
}

fn pid_spec(kind: Pid2DofKind) -> BlockSpec {
    let gains = vec![
        VarSpec::tunable("Kp", "N.m.s/rad", 1.0).non_negative().describe("proportional gain"),
        VarSpec::tunable("Ki", "N.m/rad", 1.0).positive().describe("integral gain on the error r - y"),
        VarSpec::tunable("wp", "1", 1.0).range(0.0, 1.0).describe("setpoint weight of the proportional part"),
    ];
    let mut extra = Vec::new();
    if kind == Pid2DofKind::Pid {
        extra.push(VarSpec::tunable("Kd", "N.m.s2/rad", 0.0).describe("derivative gain"));
        extra.push(VarSpec::tunable("tau", "s", 0.01).positive().describe("derivative filter time constant"));
        extra.push(VarSpec::tunable("wd", "1", 0.0).range(0.0, 1.0).describe("setpoint weight of the derivative part"));
    }
    let vars = controller_vars(gains, extra);
    let desc = match kind {
        Pid2DofKind::Pi => "2DoF PI speed controller u = Kp (wp r - y) + (Ki/s)(r - y), sampled (001 eq. 12)",
        Pid2DofKind::Pid => {
            "2DoF PID speed controller u = Kp (wp r - y) + (Ki/s)(r - y) + Kd s/(tau s + 1) (wd r - y), sampled (001 eq. 25)"
        }
    };
    BlockSpec::new(kind.name(), desc, vars).sampled()
}

static SPEC_PI: LazyLock<BlockSpec> = LazyLock::new(|| pid_spec(Pid2DofKind::Pi));
static SPEC_PID: LazyLock<BlockSpec> = LazyLock::new(|| pid_spec(Pid2DofKind::Pid));

impl Law for Pid2DofKind {
    type Gains = Pid2DofGains;
    const U_MIN: usize = Pid2Dof::U_MIN;
    fn spec(self) -> &'static BlockSpec {
        match self {
            Pid2DofKind::Pi => &SPEC_PI,
            Pid2DofKind::Pid => &SPEC_PID,
        }
    }
    fn gains(self, v: &[f64]) -> Pid2DofGains {
        let pid = self == Pid2DofKind::Pid;
        Pid2DofGains {
            kp: v[Pid2Dof::KP],
            ki: v[Pid2Dof::KI],
            wp: v[Pid2Dof::WP],
            kd: if pid { v[Pid2Dof::KD] } else { 0.0 },
            tau: if pid { v[Pid2Dof::TAU] } else { 0.0 },
            wd: if pid { v[Pid2Dof::WD] } else { 0.0 },
        }
    }
    fn realization(g: &Pid2DofGains) -> Result<StateSpace, BlockError> {
        g.state_space_aw()
    }
    /// Continuous state with integral term `i0` and the derivative filter at rest (`g = 0`).
    fn initial_hat(g: &Pid2DofGains, i0: f64, w: [f64; 2]) -> [f64; NX] {
        torsion_kernels::controller::pid2dof_initial_hat(g.tau, g.wd, i0, w[0], w[1])
    }

    /// Retune map (bumpless): keep `u_unsat` and the filtered derivative `g`; the integral term absorbs
    /// the change of the proportional and derivative terms on the current signals:
    /// `xi ← xi + Kp_old (wp_old r − y) − Kp_new (wp_new r − y) + (Kd_old − Kd_new) g`.
    fn map_hat(old: &Pid2DofGains, new: &Pid2DofGains, xh: [f64; NX], w: [f64; 2]) -> [f64; NX] {
        let [r, y] = w;
        let g = if old.tau == 0.0 { 0.0 } else { (old.wd * r - y - xh[1]) / old.tau };
        let u = old.kp * (old.wp * r - y) + xh[0] + old.kd * g;
        let g_new = if new.tau == 0.0 { 0.0 } else { g };
        let xi = u - new.kp * (new.wp * r - y) - new.kd * g_new;
        if new.tau == 0.0 {
            return [xi, 0.0];
        }
        [xi, new.wd * r - y - new.tau * g_new]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::testutil::*;
    use crate::lti::Method;
    use nalgebra::Complex;
    use torsion_core::{Block, Instance};

    const H: f64 = 1e-3;

    fn inst(kind: Pid2DofKind, vals: &[(&str, f64)]) -> Instance {
        let mut i = Instance::new("pid", Box::new(Pid2Dof::new(kind)));
        i.set("y", 0.0).unwrap();
        set_all(&mut i, vals);
        i
    }

    fn pmul(a: &[f64], b: &[f64]) -> Vec<f64> {
        let mut c = vec![0.0; a.len() + b.len() - 1];
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                c[i + j] += x * y;
            }
        }
        c
    }

    fn padd(a: &[f64], b: &[f64]) -> Vec<f64> {
        (0..a.len().max(b.len())).map(|i| a.get(i).unwrap_or(&0.0) + b.get(i).unwrap_or(&0.0)).collect()
    }

    /// 001 eq. 10: P1 = (1/s)(s² + 2ξz s + 1)/(s² + 2ξz r² s + r²), controllable canonical form.
    fn plant_001(r: f64, xz: f64) -> StateSpace {
        StateSpace::new(
            DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, -r * r, -2.0 * xz * r * r]),
            DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]),
            DMatrix::from_row_slice(1, 3, &[1.0, 2.0 * xz, 1.0]),
            DMatrix::zeros(1, 1),
        )
        .unwrap()
    }

    #[test]
    fn realization_is_001_eq_25_from_r_and_from_y() {
        let g = Pid2DofGains { kp: 1.3, ki: 0.7, wp: 0.4, kd: -0.25, tau: 0.05, wd: 0.6 };
        let ss = g.state_space().unwrap();
        for s in [Complex::new(0.3, 0.7), Complex::new(-2.0, 5.0), Complex::new(10.0, -1.0)] {
            let d = g.kd * s / (g.tau * s + 1.0);
            let from_r = g.kp * g.wp + g.ki / s + d * g.wd;
            let from_y = -(g.kp + g.ki / s + d);
            assert!((tf(&ss, 0, s) - from_r).norm() < 1e-12 * from_r.norm(), "r column at {s}");
            assert!((tf(&ss, 1, s) - from_y).norm() < 1e-12 * from_y.norm(), "y column at {s}");
        }
        let pi = Pid2DofGains { kp: 1.3, ki: 0.7, wp: 0.4, kd: 0.0, tau: 0.0, wd: 0.0 }.state_space().unwrap();
        let s = Complex::new(0.2, 0.9);
        assert!((tf(&pi, 0, s) - (1.3 * 0.4 + 0.7 / s)).norm() < 1e-14);
        assert_eq!(pi.states(), 1);
    }

    #[test]
    fn pi_closed_loop_with_the_normalized_plant_is_001_eq_13() {
        for (r, xz) in [(1.7, 0.05), (std::f64::consts::SQRT_2, 0.01), (4.0, 0.1)] {
            for (kp, ki, wp) in [(0.8, 0.3, 1.0), (2.0, 1.5, 0.5), (0.4, 0.05, 0.0)] {
                let k = Pid2DofGains { kp, ki, wp, kd: 0.0, tau: 0.0, wd: 0.0 }.state_space().unwrap();
                let cl = close_loop(&plant_001(r, xz), &k);
                // eq. 13: a3 = 2ξz r² + Kp, a2 = 2ξz Kp + r² + Ki, a1 = 2ξz Ki + Kp, a0 = Ki
                let den = [ki, 2.0 * xz * ki + kp, 2.0 * xz * kp + r * r + ki, 2.0 * xz * r * r + kp, 1.0];
                assert_coeffs(&charpoly(&cl.a), &den, 1e-12, &format!("r = {r}, Kp = {kp}, Ki = {ki}"));
                let s = Complex::new(0.3, 0.6);
                let want = (wp * kp * s + ki) * (s * s + 2.0 * xz * s + 1.0) / polyval(&den, s);
                assert!((tf(&cl, 0, s) - want).norm() < 1e-11 * want.norm(), "numerator (wp Kp s + Ki)(s²+2ξz s+1)");
            }
        }
        // PID (eq. 25): char = s² (τ s + 1) Dp(s) + N(s) [Kd s² + Kp s (τ s + 1) + Ki (τ s + 1)], Dp = s² + 2ξz r² s + r².
        let (r, xz) = (1.2, 0.03);
        let (kp, ki, kd, tau) = (0.9, 0.4, -0.3, 0.02);
        let k = Pid2DofGains { kp, ki, wp: 1.0, kd, tau, wd: 1.0 }.state_space().unwrap();
        let cl = close_loop(&plant_001(r, xz), &k);
        let dp = [r * r, 2.0 * xz * r * r, 1.0];
        let n = [1.0, 2.0 * xz, 1.0];
        let ctl = padd(&padd(&[0.0, 0.0, kd], &pmul(&[0.0, kp], &[1.0, tau])), &pmul(&[ki], &[1.0, tau]));
        let den = padd(&pmul(&pmul(&[0.0, 0.0, 1.0], &[1.0, tau]), &dp), &pmul(&n, &ctl));
        let monic: Vec<f64> = den.iter().map(|c| c / tau).collect();
        assert_coeffs(&charpoly(&cl.a), &monic, 1e-10, "PID closed loop");
    }

    #[test]
    fn zoh_derivative_step_response_is_exact_and_weights_set_the_reference_kick() {
        let (kp, ki, kd, tau) = (0.5, 2.0, 0.01, 0.01);
        let mut i = inst(Pid2DofKind::Pid, &[("Kp", kp), ("Ki", ki), ("Kd", kd), ("tau", tau), ("method", 3.0)]);
        i.initialize(0.0).unwrap();
        i.set("y", 1.0).unwrap();
        for k in 0..200 {
            let t = k as f64 * H;
            let want = -kp - ki * t - kd / tau * (-t / tau).exp();
            let u = i.get("u").unwrap();
            assert!((u - want).abs() < 1e-12, "k = {k}: {u} vs {want}");
            i.step(H).unwrap();
        }
        // reference kick = Kp wp + Kd wd / tau for ZOH and forward Euler (Dd = D); none with wp = wd = 0.
        for m in Method::ALL {
            for (wp, wd) in [(1.0, 1.0), (0.3, 0.0), (0.0, 0.0)] {
                let mut i = inst(
                    Pid2DofKind::Pid,
                    &[
                        ("Kp", kp),
                        ("Ki", ki),
                        ("Kd", kd),
                        ("tau", tau),
                        ("wp", wp),
                        ("wd", wd),
                        ("method", m.code() as f64),
                    ],
                );
                i.initialize(0.0).unwrap();
                i.set("r", 1.0).unwrap();
                let kick = i.get("u").unwrap();
                if matches!(m, Method::Zoh | Method::ForwardEuler) {
                    assert!((kick - (kp * wp + kd * wd / tau)).abs() < 1e-14, "{m:?} wp = {wp} wd = {wd}: {kick}");
                } else if wp == 0.0 && wd == 0.0 {
                    assert!(kick.abs() <= ki * H + 1e-15, "{m:?}: only the integral share, got {kick}");
                }
            }
        }
    }

    #[test]
    fn retune_is_bumpless_and_the_integral_term_absorbs_the_p_and_d_changes() {
        for m in Method::ALL {
            let mut i = inst(
                Pid2DofKind::Pid,
                &[("Kp", 0.8), ("Ki", 0.3), ("Kd", 0.02), ("tau", 0.01), ("wp", 0.5), ("wd", 0.5)],
            );
            set_all(&mut i, &[("method", m.code() as f64), ("r", 1.0)]);
            i.initialize(0.0).unwrap();
            let y = |k: usize| 0.3 * (9.0 * k as f64 * H).sin();
            for k in 0..300 {
                i.set("y", y(k)).unwrap();
                i.step(H).unwrap();
            }
            let (r, yk) = (1.0, i.get("y").unwrap());
            // (u, integral term, derivative term u − Kp (wp r − y) − i_term)
            let terms = |i: &mut Instance| {
                let g = |n: &str, i: &mut Instance| i.get(n).unwrap();
                let (u, it, kp, wp) = (g("u", i), g("i_term", i), g("Kp", i), g("wp", i));
                (u, it, u - kp * (wp * r - yk) - it)
            };
            for (p, x) in [("Ki", 0.6), ("tau", 0.004), ("wd", 1.0), ("wd", 0.0), ("tau", 0.05)] {
                let (u, it, d) = terms(&mut i);
                i.set(p, x).unwrap();
                let (u2, it2, d2) = terms(&mut i);
                assert!((u2 - u).abs() < 1e-13, "{m:?}: {p} = {x} bumped u by {}", u2 - u);
                assert!((it2 - it).abs() < 1e-13 && (d2 - d).abs() < 1e-13, "{m:?}: {p} = {x} moved a term");
            }
            let (u, it, d) = terms(&mut i);
            assert!(d.abs() > 1e-4, "the derivative term is active ({d})");
            i.set("Kp", 1.2).unwrap();
            i.set("wp", 0.25).unwrap();
            let (u2, it2, d2) = terms(&mut i);
            let dp = (1.2 * 0.25 - 0.8 * 0.5) * r - (1.2 - 0.8) * yk;
            assert!((u2 - u).abs() < 1e-13, "{m:?}: P retune bumped u by {}", u2 - u);
            assert!((it2 - it + dp).abs() < 1e-13, "{m:?}: integral term shift {} vs {}", it2 - it, -dp);
            assert!((d2 - d).abs() < 1e-13, "{m:?}: D term kept");
            i.set("Kd", 0.05).unwrap();
            let (u3, it3, d3) = terms(&mut i);
            assert!((u3 - u2).abs() < 1e-13, "{m:?}: Kd retune bumped u by {}", u3 - u2);
            assert!((d3 - d * 0.05 / 0.02).abs() < 1e-12, "{m:?}: D term scales with Kd (g kept)");
            assert!((it3 - it2 + (d3 - d2)).abs() < 1e-12, "{m:?}: integral term absorbs dKd g");
            // the new Kp and wp are in force: a reference step moves u by Kp wp (+ integral share, + D kick)
            let mut j = inst(Pid2DofKind::Pi, &[("Kp", 0.8), ("Ki", 0.3), ("method", m.code() as f64)]);
            j.initialize(0.0).unwrap();
            j.step(H).unwrap();
            j.set("Kp", 2.0).unwrap();
            j.set("wp", 0.5).unwrap();
            let u0 = j.get("u").unwrap();
            j.set("r", 1.0).unwrap();
            let kick = j.get("u").unwrap() - u0;
            let share = match m {
                Method::Tustin => 0.5,
                Method::BackwardEuler => 1.0,
                _ => 0.0,
            };
            assert!((kick - 2.0 * 0.5 - share * H * 0.3).abs() < 1e-14, "{m:?}: reference kick {kick}");
        }
    }

    #[test]
    fn clamping_freezes_the_integral_term_of_the_2dof_controller_too() {
        for kind in [Pid2DofKind::Pi, Pid2DofKind::Pid] {
            let mut i = inst(kind, &[("Kp", 0.1), ("Ki", 4.0), ("u_max", 1.0), ("r", 5.0)]);
            i.initialize(0.0).unwrap();
            for _ in 0..2000 {
                i.step(H).unwrap();
            }
            let it = i.get("i_term").unwrap();
            assert!(it <= 1.0 + 2.0 * 4.0 * 5.0 * H, "{kind:?}: integral term {it}");
            assert_eq!((i.get("u").unwrap(), i.get("at_limit").unwrap()), (1.0, 1.0));
            i.set("r", -5.0).unwrap();
            let it = i.get("i_term").unwrap();
            i.step(H).unwrap();
            assert!(i.get("i_term").unwrap() < it, "{kind:?}: an error out of saturation integrates at once");
        }
    }

    #[test]
    fn bad_parameters_are_rejected_with_variable_and_range() {
        let err = |kind, p: &str, x: f64| inst(kind, &[]).set(p, x).unwrap_err().to_string();
        let e = err(Pid2DofKind::Pi, "wp", 1.5);
        assert!(e.contains("wp = 1.5") && e.contains("[0, 1]"), "{e}");
        let e = err(Pid2DofKind::Pid, "wd", -0.1);
        assert!(e.contains("wd = -0.1") && e.contains("[0, 1]"), "{e}");
        let e = err(Pid2DofKind::Pid, "tau", 0.0);
        assert!(e.contains("tau = 0") && e.contains("(0, inf)"), "{e}");
        let e = err(Pid2DofKind::Pid, "Ki", f64::NAN);
        assert!(e.contains("Ki = NaN"), "{e}");
        let e = err(Pid2DofKind::Pi, "Ts", 0.0);
        assert!(e.contains("Ts = 0"), "{e}");
        let e = err(Pid2DofKind::Pid, "Ts", -1e-3);
        assert!(e.contains("instance 'pid' (PID2DoF)") && e.contains("Ts = -0.001") && e.contains("(0, inf)"), "{e}");
        let e = err(Pid2DofKind::Pi, "Kp", -1.0);
        assert!(e.contains("instance 'pid' (PI2DoF)") && e.contains("Kp = -1") && e.contains("[0, inf)"), "{e}");
        let e = err(Pid2DofKind::Pid, "Ki", -0.3);
        assert!(e.contains("Ki = -0.3") && e.contains("(0, inf)"), "{e}");
        let e = err(Pid2DofKind::Pid, "Kd", f64::INFINITY);
        assert!(e.contains("Kd = inf"), "{e}");
        let e = err(Pid2DofKind::Pid, "tau", f64::NAN);
        assert!(e.contains("tau = NaN"), "{e}");
        let mut b = Pid2Dof::new(Pid2DofKind::Pid);
        let mut v = b.spec().start_values();
        v[Pid2Dof::WP] = 2.0;
        assert!(b.configure(&v).unwrap_err().to_string().contains("wp = 2"));
    }
}
