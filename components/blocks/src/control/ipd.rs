//! IP, m-IP and m-IPD speed controllers of 000 Fig. 2, sampled at `Ts`.
//!
//! One implementation, three kinds (`IP`, `MIP`, `MIPD`):
//!
//! ```text
//! u_unsat = F(s) · [ (Ki/s)(r − y) − Kp·y − Kd·s·y ]        [N·m]
//! F(s)    = 1/(Td s + 1)   (MIP, MIPD)        F = 1, Kd = 0   (IP)
//! u       = min(max(u_unsat, u_min), u_max)
//! ```
//!
//! *Setpoint on I only* (000 Sec. II): the integral acts on the error `e = r − y`,
//! the P and D terms on the measurement `y` only, so a reference step gives no
//! proportional or derivative kick. The low-pass filter `F` acts on the *whole*
//! controller output; with the normalized plant `P_n = (s² + 1)/(q s³ + s)` (000
//! eq. 6) this gives the closed loops of 000 eqs. 11, 13 and 14, numerator
//! `Ki (s² + 1)` and denominator
//! `q Td s⁵ + (q + Kd) s⁴ + (Td + Kp) s³ + (1 + Ki + Kd) s² + Kp s + Ki`
//! (tested below). The m-IPD design of 000 Sec. III-C has `Kd < 0` (positive
//! derivative feedback), so `Kd` may have either sign. Physical gains are those
//! of 000 eqs. 7–10 (`Kp = Kp* Jm ωa/q`, ...); the defaults are the normalized
//! designs for `Jm = q`, `ωa = 1`: 000 eq. 23 for IP (`Ki = 1/4`, `Kp = 5/(4√2)`)
//! and eq. 41 for MIP and MIPD (`Ki = 4/21`, `Kp = 5√10/21`, `Td = Kp/4`, `Kd = 0`).
//!
//! Continuous realization, inputs `[r, y, c]` (`c`: anti-windup correction of the
//! integrator input, see [`super::engine`]):
//!
//! ```text
//! IP:        ẋi = Ki (r − y) + c,                    u_unsat = xi − Kp y
//! MIP/MIPD:  ẋi = Ki (r − y) + c
//!            ẋf = (xi − xf)/Td + (Kd/Td − Kp) y/Td,   u_unsat = xf − (Kd/Td) y
//! ```
//!
//! `xi` is the integral-term value `Ki ∫e` (N·m) and `xf = u_unsat + (Kd/Td) y`
//! the filter state (the filter output shifted so that no derivative of `y` is
//! needed). Discretization by `method` (0 Tustin, 1 backward Euler, 2 forward
//! Euler, 3 ZOH) of this model, with step `Ts`; the filter pole `−1/Td` maps to
//! `(1 − Ts/2Td)/(1 + Ts/2Td)`, `1/(1 + Ts/Td)`, `1 − Ts/Td` and `e^{−Ts/Td}`
//! respectively, so forward Euler is unstable for `Td < Ts/2`.
//!
//! Semantics (sampled block, `.sampled()`, `do_step` requires `h = Ts`): `u`,
//! `u_unsat`, `at_limit` are discrete outputs with direct feedthrough from `r`
//! and `y` (declared for every kind and method; for some combinations, e.g. MIP
//! with forward Euler or ZOH, the actual coefficient of `r` or `y` is zero).
//! `do_step` advances the state only; the outputs at `t + Ts` are written by
//! `evaluate` with the inputs present then (see [`super::engine`], "The block").
//! `initialize` sets the integral term to `i0` and the filter at rest for the
//! initial inputs (`u_unsat(t0) = i0 − Kp y(t0)`). Retuning (`Kp`, `Ki`, `Kd`,
//! `Td` between steps) is bumpless: `u_unsat` does not change at the retune
//! instant. MIP/MIPD keep the integral term and the filter output; IP keeps the
//! integral term for a `Ki` change (it stores `Ki ∫e`, not `∫e`) and shifts it by
//! `ΔKp·y` for a `Kp` change, so `i_term` is the integrator state and equals
//! `Ki ∫e` only up to such shifts. See `docs/blocks/control.md`.
//!
//! Variables: `Ts` \[s\], `method`, `Kp` [N·m·s/rad], `Ki` [N·m/rad], `u_min`,
//! `u_max` [N·m], `aw`, `Kaw` [1/s], `i0` [N·m]; inputs `r` reference speed,
//! `y` measured motor speed [rad/s]; outputs `u` limited torque command, `u_unsat`
//! unlimited command [N·m], `at_limit` (−1/0/+1); local `i_term` integral-term
//! value [N·m]; MIP and MIPD also `Td` \[s\], MIPD also `Kd` [N·m·s²/rad].

use super::engine::{controller_vars, without_correction, Controller, Law, NX};
use crate::lti::StateSpace;
use nalgebra::DMatrix;
use std::sync::LazyLock;
use torsion_core::{BlockError, BlockSpec, VarSpec};
use torsion_design::Controller as Kind;

/// Physical gains; `td = 0` (then `kd = 0`) is the IP controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IpdGains {
    /// N·m·s/rad.
    pub kp: f64,
    /// N·m/rad.
    pub ki: f64,
    /// N·m·s²/rad.
    pub kd: f64,
    /// s; 0 = no filter.
    pub td: f64,
}

impl IpdGains {
    fn check(&self) -> Result<(), BlockError> {
        let finite = [self.kp, self.ki, self.kd, self.td].iter().all(|x| x.is_finite());
        if !finite || self.td < 0.0 || (self.td == 0.0 && self.kd != 0.0) {
            return Err(BlockError::inconsistent(format!(
                "IP/MIP/MIPD gains must be finite with Td >= 0, and Kd = 0 when Td = 0 (got {self:?})"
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
        let IpdGains { kp, ki, kd, td } = *self;
        if td == 0.0 {
            StateSpace::new(
                DMatrix::from_element(1, 1, 0.0),
                DMatrix::from_row_slice(1, 3, &[ki, -ki, 1.0]),
                DMatrix::from_element(1, 1, 1.0),
                DMatrix::from_row_slice(1, 3, &[0.0, -kp, 0.0]),
            )
        } else {
            StateSpace::new(
                DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 1.0 / td, -1.0 / td]),
                DMatrix::from_row_slice(2, 3, &[ki, -ki, 1.0, 0.0, (kd / td - kp) / td, 0.0]),
                DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
                DMatrix::from_row_slice(1, 3, &[0.0, -kd / td, 0.0]),
            )
        }
    }
}

/// IP / m-IP / m-IPD controller block: the shared [`Controller`] with the law of this module.
pub type Ipd = Controller<Kind>;

impl Controller<Kind> {
    value_refs! {
        /// Parameter `Ts`: sample time (s, > 0); `do_step` requires `h = Ts`.
        TS = 0 => "Ts",
        /// Parameter `method` (integer): discretization, 0 Tustin, 1 backward Euler, 2 forward Euler, 3 ZOH.
        METHOD = 1 => "method",
        /// Parameter `Kp` (tunable): proportional gain on the measurement `y` (N·m·s/rad, ≥ 0).
        KP = 2 => "Kp",
        /// Parameter `Ki` (tunable): integral gain on the error `r − y` (N·m/rad, > 0).
        KI = 3 => "Ki",
        /// Parameter `u_min` (tunable): lower output limit (N·m).
        U_MIN = 4 => "u_min",
        /// Parameter `u_max` (tunable): upper output limit (N·m, ≥ `u_min`).
        U_MAX = 5 => "u_max",
        /// Parameter `aw` (integer): anti-windup, 0 none, 1 conditional integration, 2 back-calculation.
        AW = 6 => "aw",
        /// Parameter `Kaw` (tunable): back-calculation gain (1/s, `0 < Kaw Ts ≤ 1` when `aw = 2`).
        KAW = 7 => "Kaw",
        /// Parameter `i0`: integral term at `t0` (N·m).
        I0 = 8 => "i0",
        /// Input `r`: reference speed (rad/s).
        R = 9 => "r",
        /// Input `y`: measured motor speed (rad/s); must be connected.
        Y = 10 => "y",
        /// Output `u`: torque command limited to `[u_min, u_max]` (N·m).
        U = 11 => "u",
        /// Output `u_unsat`: torque command before the limit (N·m).
        U_UNSAT = 12 => "u_unsat",
        /// Output `at_limit` (integer): `+1` when `u_unsat > u_max`, `−1` when `u_unsat < u_min`, else 0.
        AT_LIMIT = 13 => "at_limit",
        /// Local `i_term`: integral-term value, the integrator state `x̂₀` (N·m).
        I_TERM = 14 => "i_term",
        /// Parameter `Td` (tunable): time constant of the output filter (s, > 0). MIP and MIPD only.
        TD = 15 => "Td",
        /// Parameter `Kd` (tunable): derivative gain on `y` (N·m·s²/rad, either sign). MIPD only.
        KD = 16 => "Kd",
    }

    /// An unconfigured controller of `kind`; its gains are read from the value vector at `configure`.
    pub fn new(kind: Kind) -> Self {
        Controller::with(kind, IpdGains { kp: 0.0, ki: 0.0, kd: 0.0, td: 0.0 })
    }
}

fn ipd_spec(kind: Kind) -> BlockSpec {
    let (kp, ki, td) = match kind {
        Kind::Ip => (5.0 / (4.0 * 2f64.sqrt()), 0.25, 0.0),
        _ => {
            let kp = 5.0 * 10f64.sqrt() / 21.0;
            (kp, 4.0 / 21.0, kp / 4.0)
        }
    };
    let gains = vec![
        VarSpec::tunable("Kp", "N.m.s/rad", kp).non_negative().describe("proportional gain on the measurement y"),
        VarSpec::tunable("Ki", "N.m/rad", ki).positive().describe("integral gain on the error r - y"),
    ];
    let mut extra = Vec::new();
    if kind != Kind::Ip {
        extra.push(VarSpec::tunable("Td", "s", td).positive().describe("time constant of the output filter"));
    }
    if kind == Kind::Mipd {
        extra.push(
            VarSpec::tunable("Kd", "N.m.s2/rad", 0.0).describe("derivative gain on y (negative in the 000 design)"),
        );
    }
    let vars = controller_vars(gains, extra);
    let desc = match kind {
        Kind::Ip => "IP speed controller u = (Ki/s)(r - y) - Kp y, sampled (000 Fig. 2a)",
        Kind::Mip => "m-IP speed controller u = [(Ki/s)(r - y) - Kp y]/(Td s + 1), sampled (000 Fig. 2b)",
        Kind::Mipd => "m-IPD speed controller u = [(Ki/s)(r - y) - Kp y - Kd s y]/(Td s + 1), sampled (000 Fig. 2c)",
    };
    BlockSpec::new(kind.kind(), desc, vars).sampled()
}

static SPEC_IP: LazyLock<BlockSpec> = LazyLock::new(|| ipd_spec(Kind::Ip));
static SPEC_MIP: LazyLock<BlockSpec> = LazyLock::new(|| ipd_spec(Kind::Mip));
static SPEC_MIPD: LazyLock<BlockSpec> = LazyLock::new(|| ipd_spec(Kind::Mipd));

impl Law for Kind {
    type Gains = IpdGains;
    const U_MIN: usize = Ipd::U_MIN;
    fn spec(self) -> &'static BlockSpec {
        match self {
            Kind::Ip => &SPEC_IP,
            Kind::Mip => &SPEC_MIP,
            Kind::Mipd => &SPEC_MIPD,
        }
    }
    fn gains(self, v: &[f64]) -> IpdGains {
        IpdGains {
            kp: v[Ipd::KP],
            ki: v[Ipd::KI],
            kd: if self == Kind::Mipd { v[Ipd::KD] } else { 0.0 },
            td: if self == Kind::Ip { 0.0 } else { v[Ipd::TD] },
        }
    }
    fn realization(g: &IpdGains) -> Result<StateSpace, BlockError> {
        g.state_space_aw()
    }
    /// Continuous state with integral term `i0` and the filter at rest for `w = [r, y]`.
    fn initial_hat(g: &IpdGains, i0: f64, w: [f64; 2]) -> [f64; NX] {
        torsion_kernels::controller::ipd_initial_hat(g.kp, g.kd, g.td, i0, w[1])
    }

    /// Retune map (bumpless): keep `u_unsat`. With a filter (m-IP, m-IPD) the integral term and the filter
    /// output `u_unsat = xf − (Kd/Td) y` are kept; without one (IP, `u_unsat = xi − Kp y`) the integral
    /// term absorbs the proportional change: `xi ← xi + (Kp_new − Kp_old) y`.
    fn map_hat(old: &IpdGains, new: &IpdGains, xh: [f64; NX], w: [f64; 2]) -> [f64; NX] {
        let uf = if old.td == 0.0 { xh[0] - old.kp * w[1] } else { xh[1] - old.kd / old.td * w[1] };
        if new.td == 0.0 {
            return [uf + new.kp * w[1], 0.0];
        }
        [xh[0], uf + new.kd / new.td * w[1]]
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

    fn inst(kind: Kind, vals: &[(&str, f64)]) -> Instance {
        let mut i = Instance::new("ctl", Box::new(Ipd::new(kind)));
        i.set("y", 0.0).unwrap();
        set_all(&mut i, vals);
        i
    }

    /// Share of the current sample in the integral term: Tustin 1/2, BE 1, FE/ZOH 0.
    fn share(m: Method) -> f64 {
        match m {
            Method::Tustin => 0.5,
            Method::BackwardEuler => 1.0,
            Method::ForwardEuler | Method::Zoh => 0.0,
        }
    }

    #[test]
    fn continuous_closed_loop_with_the_normalized_plant_is_000_eqs_11_13_14() {
        let pts = [Complex::new(0.3, 0.7), Complex::new(-0.2, 1.9), Complex::new(2.0, -0.5)];
        for q in [0.3, 0.6705, 0.7964] {
            // (kp, ki, kd, td): IP eq. 23, m-IP eq. 41, and an m-IPD point with Kd < 0 (000 Sec. III-C).
            let kp41 = 5.0 * 10f64.sqrt() / 21.0;
            let cases = [
                (5.0 / (4.0 * 2f64.sqrt()), 0.25, 0.0, 0.0),
                (kp41, 4.0 / 21.0, 0.0, kp41 / 4.0),
                (1.3, 0.35, -0.4 * q, 0.07),
            ];
            for (kp, ki, kd, td) in cases {
                let g = IpdGains { kp, ki, kd, td };
                let cl = close_loop(&normalized_plant(q), &g.state_space().unwrap());
                // eq. 14 (eq. 13 for kd = 0, eq. 11 for td = kd = 0), ascending powers
                let den = [ki, kp, 1.0 + ki + kd, td + kp, q + kd, q * td];
                let den = if td == 0.0 { &den[..5] } else { &den[..] };
                let lead = *den.last().unwrap();
                let monic: Vec<f64> = den.iter().map(|c| c / lead).collect();
                assert_coeffs(&charpoly(&cl.a), &monic, 1e-11, &format!("q = {q}, {g:?}"));
                for s in pts {
                    let want = ki * (s * s + 1.0) / polyval(den, s);
                    let got = tf(&cl, 0, s);
                    assert!((got - want).norm() < 1e-10 * want.norm(), "numerator Ki(s^2+1): {got} vs {want}");
                }
            }
        }
    }

    #[test]
    fn ip_step_response_is_ki_t_with_the_methods_half_sample_shares() {
        let (kp, ki) = (0.7, 2.0);
        for m in Method::ALL {
            let c = m.code() as f64;
            // r = 1 present at t0: the integral term starts at 0 for every method, u = Ki t exactly.
            let mut a = inst(Kind::Ip, &[("Kp", kp), ("Ki", ki), ("method", c), ("r", 1.0)]);
            a.initialize(0.0).unwrap();
            // r steps to 1 just after t0 (after initialization at r = 0): the current sample's share shows.
            let mut b = inst(Kind::Ip, &[("Kp", kp), ("Ki", ki), ("method", c)]);
            b.initialize(0.0).unwrap();
            b.set("r", 1.0).unwrap();
            for k in 0..=1000 {
                let t = k as f64 * H;
                let ua = a.get("u").unwrap();
                let ub = b.get("u").unwrap();
                assert!((ua - ki * t).abs() < 1e-12, "{m:?} k = {k}: u = {ua}, Ki t = {}", ki * t);
                let want = ki * (t + share(m) * H);
                assert!((ub - want).abs() < 1e-12, "{m:?} k = {k}: u = {ub}, want {want}");
                a.step(H).unwrap();
                b.step(H).unwrap();
            }
        }
    }

    #[test]
    fn p_acts_on_y_only_a_reference_step_moves_u_only_by_the_integrals_first_sample() {
        let (kp, ki) = (0.9, 3.0);
        for m in Method::ALL {
            let c = m.code() as f64;
            let mut i = inst(Kind::Ip, &[("Kp", kp), ("Ki", ki), ("method", c), ("y", 0.5), ("r", 0.5)]);
            i.initialize(0.0).unwrap();
            i.step(H).unwrap();
            let u0 = i.get("u").unwrap();
            assert!((u0 + kp * 0.5).abs() < 1e-15, "zero error: u = -Kp y");
            i.set("r", 1.5).unwrap();
            let du = i.get("u").unwrap() - u0;
            assert!((du - share(m) * H * ki * 1.0).abs() < 1e-14, "{m:?}: reference kick {du}");
            i.set("r", 0.5).unwrap();
            i.set("y", 1.0).unwrap();
            let du = i.get("u").unwrap() - u0;
            let want = -kp * 0.5 - share(m) * H * ki * 0.5;
            assert!((du - want).abs() < 1e-14, "{m:?}: measurement step {du} vs {want}");
            // m-IP: the filter acts on the whole output, so the reference jump is at most the integral's share.
            let mut f = inst(Kind::Mip, &[("Kp", kp), ("Ki", ki), ("Td", 0.01), ("method", c)]);
            f.initialize(0.0).unwrap();
            f.set("r", 1.0).unwrap();
            let du = f.get("u").unwrap();
            assert!(du.abs() <= share(m) * H * ki + 1e-15, "{m:?}: m-IP reference jump {du}");
            if matches!(m, Method::Zoh | Method::ForwardEuler) {
                assert_eq!(du, 0.0);
            }
        }
    }

    #[test]
    fn filter_pole_maps_by_method_and_forward_euler_below_td_half_ts_is_refused() {
        let td = 0.02;
        let x = H / td;
        for m in Method::ALL {
            let mut i = inst(Kind::Mip, &[("Td", td), ("method", m.code() as f64)]);
            i.initialize(0.0).unwrap();
            let mut b = Ipd::new(Kind::Mip);
            let mut v = i.values().to_vec();
            b.configure(&v).unwrap();
            b.initialize(0.0, &mut v).unwrap();
            let want = match m {
                Method::Tustin => (1.0 - x / 2.0) / (1.0 + x / 2.0),
                Method::BackwardEuler => 1.0 / (1.0 + x),
                Method::ForwardEuler => 1.0 - x,
                Method::Zoh => (-x).exp(),
            };
            assert!((b.mats().ad[1][1] - want).abs() < 1e-14, "{m:?}: {} vs {want}", b.mats().ad[1][1]);
            assert_eq!(b.mats().ad[0], [1.0, 0.0], "integrator row");
        }
        // Td = 0.4 Ts: forward Euler pole 1 - 2.5 = -1.5, a measurement pulse would grow by 1.5 per
        // sample: refused at initialization with the pole (docs/reliability.md); the others stay bounded.
        for m in Method::ALL {
            let mut i = inst(Kind::Mip, &[("Td", 0.4 * H), ("Kp", 1.0), ("Ki", 0.1), ("method", m.code() as f64)]);
            if m == Method::ForwardEuler {
                let e = i.initialize(0.0).unwrap_err().to_string();
                assert!(e.contains("discrete pole of magnitude 1.5 > 1") && e.contains("smaller Ts"), "{e}");
                continue;
            }
            i.initialize(0.0).unwrap();
            i.set("y", 1.0).unwrap();
            i.step(H).unwrap();
            i.set("y", 0.0).unwrap();
            let mut peak: f64 = 0.0;
            for _ in 0..60 {
                i.step(H).unwrap();
                peak = peak.max(i.get("u_unsat").unwrap().abs());
            }
            assert!(peak < 2.0, "{m:?} stays bounded, peak {peak}");
        }
    }

    #[test]
    fn integrator_does_not_wind_up_during_a_long_saturation() {
        // y stalled at 0, r = 10, limit +-1: e = 10, Ki e = 50 N.m/s.
        let (ki, e) = (5.0, 10.0);
        for m in Method::ALL {
            let run = |aw: f64, kaw: f64| {
                let mut i = inst(
                    Kind::Ip,
                    &[("Ki", ki), ("Kp", 0.5), ("method", m.code() as f64), ("u_max", 1.0), ("u_min", -1.0)],
                );
                set_all(&mut i, &[("aw", aw), ("Kaw", kaw), ("r", e)]);
                i.initialize(0.0).unwrap();
                let mut hist = Vec::new();
                for _ in 0..5000 {
                    i.step(H).unwrap();
                    hist.push((i.get("i_term").unwrap(), i.get("u").unwrap(), i.get("at_limit").unwrap()));
                }
                hist
            };
            let none = run(0.0, 0.0);
            let last = none.last().unwrap();
            assert!((last.0 - ki * e * 5.0).abs() < 1e-9, "{m:?}: free integrator winds to Ki e t");
            assert_eq!((last.1, last.2), (1.0, 1.0));
            let clamp = run(1.0, 0.0);
            assert!(clamp.iter().all(|s| s.0 <= 1.0 + 2.0 * H * ki * e), "{m:?}: clamped integral term bounded");
            assert!(clamp[100..].iter().all(|s| s.0 == clamp[100].0 && s.1 == 1.0 && s.2 == 1.0), "{m:?}: frozen");
            // back-calculation fixed point: Ki e + Kaw (u_max - u_unsat) = 0  =>  u_unsat = 1 + Ki e / Kaw.
            let kaw = 100.0;
            let back = run(2.0, kaw);
            let want = 1.0 + ki * e / kaw;
            assert!((back.last().unwrap().0 - want).abs() < 1e-9, "{m:?}: {:?} vs {want}", back.last());
        }
    }

    /// Speed loop with a rigid inertia `J ω' = u` (exact for held u), step r = 100 rad/s, |u| <= 1 N.m.
    /// Returns (overshoot rad/s, settling time s into a +-1 % band, max integral term).
    fn rigid_loop(aw: f64, kaw: f64) -> (f64, f64, f64) {
        let j = 0.01;
        let mut c = inst(Kind::Ip, &[("Kp", 1.0), ("Ki", 25.0), ("u_max", 1.0), ("u_min", -1.0)]);
        set_all(&mut c, &[("aw", aw), ("Kaw", kaw), ("r", 100.0)]);
        c.initialize(0.0).unwrap();
        let (mut w, mut peak, mut settle, mut imax) = (0.0f64, 0.0f64, 0.0, 0.0f64);
        for k in 0..8000 {
            c.set("y", w).unwrap();
            let u = c.get("u").unwrap();
            imax = imax.max(c.get("i_term").unwrap());
            c.step(H).unwrap();
            w += H * u / j;
            peak = peak.max(w);
            if (w - 100.0).abs() > 1.0 {
                settle = (k + 1) as f64 * H;
            }
        }
        (peak - 100.0, settle, imax)
    }

    #[test]
    fn anti_windup_recovers_faster_than_a_free_integrator() {
        let (os0, ts0, i0) = rigid_loop(0.0, 0.0);
        let (os1, ts1, i1) = rigid_loop(1.0, 0.0);
        let (os2, ts2, i2) = rigid_loop(2.0, 200.0);
        // ω reaches 100 rad/s after 1 s at the limit (J = 0.01, u = 1) in every case.
        assert!(ts1 < ts0 && ts2 < ts0, "settling: none {ts0}, clamp {ts1}, back {ts2}");
        assert!(os1 < 0.5 * os0 && os2 < 0.5 * os0, "overshoot: none {os0}, clamp {os1}, back {os2}");
        assert!(i0 > 10.0 * i1.max(i2), "integral term: none {i0}, clamp {i1}, back {i2}");
        assert!(ts1 < 1.5 && ts2 < 1.5, "with anti-windup settled soon after the 1 s ramp: {ts1}, {ts2}");
    }

    #[test]
    fn retune_is_bumpless_for_every_ip_kind_and_method() {
        for m in Method::ALL {
            let c = m.code() as f64;
            let mut i =
                inst(Kind::Mipd, &[("Kp", 0.8), ("Ki", 0.3), ("Td", 0.05), ("Kd", -0.1), ("method", c), ("r", 1.0)]);
            i.initialize(0.0).unwrap();
            for k in 0..300 {
                i.set("y", 0.3 * (7.0 * k as f64 * H).sin()).unwrap();
                i.step(H).unwrap();
            }
            for (p, x) in [("Kp", 1.1), ("Ki", 0.5), ("Td", 0.02), ("Kd", -0.2), ("Kd", 0.0), ("Td", 0.3)] {
                let (u, it) = (i.get("u").unwrap(), i.get("i_term").unwrap());
                i.set(p, x).unwrap();
                let (u2, it2) = (i.get("u").unwrap(), i.get("i_term").unwrap());
                assert!((u2 - u).abs() < 1e-13, "{m:?}: retune {p} = {x} bumped u by {}", u2 - u);
                assert!((it2 - it).abs() < 1e-13, "{m:?}: retune {p} moved the integral term");
                i.step(H).unwrap();
            }
            // IP: Ki does not bump; a Kp change is absorbed by the integral term (+dKp y); afterwards the
            // integral grows with the new Ki and a measurement step acts with the new Kp.
            let mut i = inst(Kind::Ip, &[("Kp", 0.8), ("Ki", 0.3), ("method", c), ("r", 1.0), ("y", 0.4)]);
            i.initialize(0.0).unwrap();
            for _ in 0..50 {
                i.step(H).unwrap();
            }
            let (u, it) = (i.get("u").unwrap(), i.get("i_term").unwrap());
            i.set("Ki", 0.9).unwrap();
            assert!((i.get("u").unwrap() - u).abs() < 1e-15, "{m:?}: Ki bump");
            i.set("Kp", 1.3).unwrap();
            let du = i.get("u").unwrap() - u;
            assert!(du.abs() < 1e-14, "{m:?}: Kp retune bumped u by {du}");
            let dit = i.get("i_term").unwrap() - it;
            assert!((dit - 0.5 * 0.4).abs() < 1e-14, "{m:?}: integral term shift {dit}, want dKp y = 0.2");
            let u1 = i.get("u").unwrap();
            i.step(H).unwrap();
            let slope = (i.get("u").unwrap() - u1) / H;
            assert!((slope - 0.9 * 0.6).abs() < 1e-9, "{m:?}: new Ki in force: slope {slope}");
            let u2 = i.get("u").unwrap();
            i.set("y", 0.5).unwrap();
            let dy_kick = i.get("u").unwrap() - u2;
            let want = -1.3 * 0.1 - share(m) * H * 0.9 * 0.1;
            assert!((dy_kick - want).abs() < 1e-14, "{m:?}: new Kp in force: {dy_kick} vs {want}");
        }
    }

    #[test]
    fn a_retune_puts_exactly_the_new_gains_in_force_without_moving_the_output() {
        for kind in [Kind::Ip, Kind::Mip, Kind::Mipd] {
            for m in Method::ALL {
                let mut b = Ipd::new(kind);
                let mut v = b.spec().start_values();
                v[Ipd::METHOD] = m.code() as f64;
                v[Ipd::R] = 1.0;
                b.configure(&v).unwrap();
                b.initialize(0.0, &mut v).unwrap();
                for k in 0..40 {
                    v[Ipd::Y] = 0.5 * (0.1 * k as f64).sin();
                    b.do_step(k as f64 * H, H, &mut v).unwrap();
                }
                // do_step only advances the state: the outputs at t_40 come from evaluate.
                b.evaluate(40.0 * H, &mut v).unwrap();
                let u = v[Ipd::U];
                v[Ipd::KP] *= 1.7;
                v[Ipd::KI] *= 0.6;
                if kind != Kind::Ip {
                    v[Ipd::TD] *= 0.5;
                }
                if kind == Kind::Mipd {
                    v[Ipd::KD] = -0.01;
                }
                b.configure(&v).unwrap();
                b.evaluate(40.0 * H, &mut v).unwrap();
                assert!((v[Ipd::U] - u).abs() < 1e-13, "{kind:?} {m:?}: bump {}", v[Ipd::U] - u);
                let mut fresh = Ipd::new(kind);
                fresh.configure(&v).unwrap();
                assert_eq!(b.mats(), fresh.mats(), "{kind:?} {m:?}: the new gains are in force");
                assert_eq!(b.gains(), fresh.gains());
            }
        }
    }

    #[test]
    fn bad_parameters_are_rejected_with_variable_and_range() {
        let err = |kind: Kind, p: &str, x: f64| inst(kind, &[]).set(p, x).unwrap_err().to_string();
        let e = err(Kind::Ip, "Ts", 0.0);
        assert!(e.contains("Ts = 0") && e.contains("(0, inf)"), "{e}");
        let e = err(Kind::Ip, "Ts", -1e-3);
        assert!(e.contains("Ts = -0.001"), "{e}");
        let e = err(Kind::Mip, "Td", 0.0);
        assert!(e.contains("Td = 0") && e.contains("(0, inf)"), "{e}");
        let e = err(Kind::Mipd, "Td", -0.1);
        assert!(e.contains("Td = -0.1"), "{e}");
        let e = err(Kind::Mipd, "Kd", f64::NAN);
        assert!(e.contains("Kd = NaN"), "{e}");
        let e = err(Kind::Ip, "Kp", f64::NAN);
        assert!(e.contains("Kp = NaN"), "{e}");
        // instance, kind, variable, value and range in one message
        let e = err(Kind::Mipd, "Kp", -0.5);
        assert!(e.contains("instance 'ctl' (MIPD)") && e.contains("Kp = -0.5") && e.contains("[0, inf)"), "{e}");
        let e = err(Kind::Mip, "Ki", -2.0);
        assert!(e.contains("instance 'ctl' (MIP)") && e.contains("Ki = -2") && e.contains("(0, inf)"), "{e}");
        let e = err(Kind::Ip, "Ki", f64::INFINITY);
        assert!(e.contains("Ki = inf") && e.contains("(0, inf)"), "{e}");
        let e = err(Kind::Mipd, "Kd", f64::NEG_INFINITY);
        assert!(e.contains("Kd = -inf"), "{e}");
        let e = err(Kind::Mip, "Td", f64::INFINITY);
        assert!(e.contains("Td = inf"), "{e}");
        let e = err(Kind::Ip, "Kaw", -1.0);
        assert!(e.contains("Kaw = -1") && e.contains("[0, inf)"), "{e}");
        let e = err(Kind::Ip, "Ts", f64::NAN);
        assert!(e.contains("instance 'ctl' (IP)") && e.contains("Ts = NaN") && e.contains("(0, inf)"), "{e}");
        let e = err(Kind::Ip, "Ki", 0.0);
        assert!(e.contains("Ki = 0") && e.contains("(0, inf)"), "{e}");
        let e = err(Kind::Ip, "method", 4.0);
        assert!(e.contains("method = 4") && e.contains("[0, 3]"), "{e}");
        let e = err(Kind::Ip, "aw", 1.5);
        assert!(e.contains("aw = 1.5"), "{e}");
        // cross-parameter checks in configure
        let mut i = inst(Kind::Ip, &[("u_min", 2.0), ("u_max", 1.0)]);
        let e = i.initialize(0.0).unwrap_err().to_string();
        assert!(e.contains("u_min = 2") && e.contains("u_max = 1"), "{e}");
        let mut i = inst(Kind::Ip, &[("aw", 2.0)]);
        let e = i.initialize(0.0).unwrap_err().to_string();
        assert!(e.contains("Kaw = 0") && e.contains("(0, 1/Ts]"), "{e}");
        // a rejected retune while stepping is rolled back
        let mut i = inst(Kind::Ip, &[("u_max", 1.0)]);
        i.initialize(0.0).unwrap();
        assert!(i.set("u_min", 5.0).is_err());
        assert_eq!(i.get("u_min").unwrap(), -1e9);
        // wrong step size for a sampled block
        let e = i.step(2e-3).unwrap_err().to_string();
        assert!(e.contains("sample time"), "{e}");
        // the unchecked path (configure called directly) does not let NaN through either
        let mut b = Ipd::new(Kind::Mip);
        let mut v = b.spec().start_values();
        v[Ipd::KP] = f64::NAN;
        let e = b.configure(&v).unwrap_err().to_string();
        assert!(e.contains("Kp = NaN"), "{e}");
    }

    #[test]
    fn snapshot_restore_continues_identically() {
        let mut a = inst(Kind::Mipd, &[("Kd", -0.05), ("r", 1.0), ("y", 0.2), ("u_max", 0.5), ("method", 1.0)]);
        a.initialize(0.0).unwrap();
        for _ in 0..20 {
            a.step(H).unwrap();
        }
        let snap = a.snapshot().unwrap();
        a.step(H).unwrap();
        let mut b = Instance::new("ctl2", Box::new(Ipd::new(Kind::Mipd)));
        b.restore(&snap).unwrap();
        b.step(H).unwrap();
        assert_eq!(b.get("u").unwrap(), a.get("u").unwrap());
        assert_eq!(b.get("u_unsat").unwrap(), a.get("u_unsat").unwrap());
        assert_eq!(b.get("i_term").unwrap(), a.get("i_term").unwrap());
    }
}
