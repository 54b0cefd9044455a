//! Performance indices of 001: the bandwidth `J1` (eq. 21) and the vibration-damping index `J2` (eq. 22).
//!
//! # J1 (eq. 21)
//! `J1 = ω₀^max`, the −3 dB bandwidth of `P_l^cl` (reference → load speed, eq. 14): the first `ω`
//! where `|P_l^cl(iω)| < |P_l^cl(0)|/√2` (`P_l^cl(0) = 1`), **provided** `‖P_l^cl‖∞ < M_T^max`;
//! otherwise the controller is disqualified (`j1 = None`). Both are exact ([`crate::freq`]).
//! The paper prints no `M_T^max`; it is an argument here. [`DEFAULT_M_T`] = √2 (+3 dB, the mirror
//! of the −3 dB bandwidth level) is only a suggestion: the Sec. 4 PI optimum has a peak 1.3410
//! (admissible for `M_T > 1.3410`), the Sec. 4 PID example a peak 1.5313 (admissible only for
//! `M_T > 1.5313`, so **not** under √2) — see docs/papers.md.
//!
//! # J2 (eq. 22)
//! The printed equation has `S_l^cl` in numerator and denominator; the text says the denominator is
//! the open loop (`K_p = K_i = 0`):
//! `J2 = ‖S_l^cl W‖∞ / ‖S_l^ol W‖∞`, `W(s) = s/(s + r)`, `S_l^ol = P_ll = m_l/(sΔ)`.
//! `S_l^ol` has the rigid-body pole at `s = 0`, which the zero of `W` cancels: the common factor `s`
//! is removed exactly ([`Tf::cancel_origin`]: the zero constant coefficients of `s·m_l` and
//! `sΔ(s+r)`), leaving the stable `m_l/(Δ(s+r))`. `J2` does not depend on `w_p`, `w_d`.

use crate::closed_loop::{normalized_loops, Pid2Dof};
use crate::error::DesignError;
use crate::freq::Peak;
use crate::placement::{check_xi_star, omega_max, place_pi, PiPlacement};
use crate::poly::Poly;
use crate::tf::Tf;
use crate::twomass::NormalizedPlant;
use serde::{Deserialize, Serialize};
use torsion_core::Num;

/// Suggested `M_T^max` of eq. 21: √2 (+3 dB). Not printed in 001 (module doc).
pub const DEFAULT_M_T: f64 = std::f64::consts::SQRT_2;

/// `J1` of one loop: bandwidth, peak, and `J1` (`None` when the peak is `≥ M_T`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct J1Eval {
    /// −3 dB bandwidth of `P_l^cl` (`None` when `|P_l^cl(iω)|` never drops below `|P_l^cl(0)|/√2`).
    pub bandwidth: Option<f64>,
    /// `‖P_l^cl‖∞` and where it is attained.
    pub peak: Peak,
    /// `J1`: the bandwidth when the peak is `< M_T`, else `None`.
    pub j1: Option<f64>,
}

/// `J1` at one `ω*` of the PI parametrization.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct J1Point {
    /// The assigned `ω*`.
    pub w_s: f64,
    /// The PI placed there.
    pub gains: PiPlacement,
    /// `J1` of its loop.
    pub eval: J1Eval,
}

fn check_mt(m_t: f64) -> Result<f64, DesignError> {
    if m_t.is_finite() && m_t > 0.0 {
        Ok(m_t)
    } else {
        Err(DesignError::out_of_range("M_T", m_t, "finite and > 0 (≤ 1 disqualifies every loop: |P_l^cl(0)| = 1)"))
    }
}

/// `J1` of a reference → load-speed loop `P_l^cl` (eq. 21).
pub fn j1_of(pl: &Tf, m_t: f64) -> Result<J1Eval, DesignError> {
    check_mt(m_t)?;
    let peak = pl.hinf_norm()?;
    let bandwidth = pl.bandwidth_3db()?;
    Ok(J1Eval { bandwidth, peak, j1: bandwidth.filter(|_| peak.gain < m_t) })
}

/// `J1` of the PI placed at `(ξ*, ω*)` with setpoint weight `w_p`.
pub fn j1_pi(plant: &NormalizedPlant, xi_s: f64, w_s: f64, wp: f64, m_t: f64) -> Result<J1Point, DesignError> {
    let gains = place_pi(plant, xi_s, w_s)?;
    let l = normalized_loops(plant, &Pid2Dof::pi(gains.kp, gains.ki, wp))?;
    Ok(J1Point { w_s, gains, eval: j1_of(&l.pl, m_t)? })
}

/// `J1` on `ω*_k = k ω*_max / n`, `k = 1..=n` (Fig. 4's ingredient).
pub fn j1_curve(plant: &NormalizedPlant, xi_s: f64, wp: f64, m_t: f64, n: usize) -> Result<Vec<J1Point>, DesignError> {
    let w_max = omega_max(plant, check_xi_star(xi_s)?)?.w_max;
    let n = n.max(1);
    (1..=n).map(|k| j1_pi(plant, xi_s, w_max * k as f64 / n as f64, wp, m_t)).collect()
}

/// The admissible `ω*` maximizing `J1`: the best of an `n`-point grid ([`j1_curve`]), refined by
/// golden section on the neighbouring grid cells (disqualified points count as `J1 = −1`).
/// `NoSolution` when no grid point is admissible.
pub fn j1_argmax(plant: &NormalizedPlant, xi_s: f64, wp: f64, m_t: f64, n: usize) -> Result<J1Point, DesignError> {
    let curve = j1_curve(plant, xi_s, wp, m_t, n)?;
    let val = |p: &J1Point| p.eval.j1.unwrap_or(-1.0);
    let (i, best) = curve
        .iter()
        .enumerate()
        .max_by(|a, b| val(a.1).total_cmp(&val(b.1)))
        .map(|(i, p)| (i, *p))
        .ok_or_else(|| DesignError::NoSolution("empty ω* grid".into()))?;
    if best.eval.j1.is_none() {
        return Err(DesignError::NoSolution(format!(
            "no admissible PI for J1 at r = {}, ξ* = {}, w_p = {}: ‖P_l^cl‖∞ ≥ M_T = {} on the whole grid",
            Num(plant.r),
            Num(xi_s),
            Num(wp),
            Num(m_t)
        )));
    }
    let lo = if i == 0 { 0.5 * curve[0].w_s } else { curve[i - 1].w_s };
    let hi = curve.get(i + 1).map_or(best.w_s, |p| p.w_s);
    let f = |w: f64| j1_pi(plant, xi_s, w, wp, m_t).ok();
    let mut out = best;
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (lo, hi);
    for _ in 0..60 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        let (pc, pd) = (f(c), f(d));
        for p in [pc, pd].into_iter().flatten() {
            if val(&p) > val(&out) {
                out = p;
            }
        }
        if pc.map_or(-1.0, |p| val(&p)) > pd.map_or(-1.0, |p| val(&p)) {
            b = d;
        } else {
            a = c;
        }
    }
    Ok(out)
}

/// `W(s) = s/(s + r)` of eq. 22.
pub fn weight_w(plant: &NormalizedPlant) -> Tf {
    Tf::new(Poly::s(), Poly::new(&[plant.r, 1.0]))
}

/// The `ω*` minimizing `J2` of the PI family on `(0, ω*_max]`: best of an `n`-point grid, refined by
/// golden section on the neighbouring cells. Returns `(ω*, J2)`.
pub fn j2_argmin(plant: &NormalizedPlant, xi_s: f64, n: usize) -> Result<(f64, f64), DesignError> {
    let w_max = omega_max(plant, check_xi_star(xi_s)?)?.w_max;
    let n = n.max(2);
    let grid: Vec<f64> = (1..=n).map(|k| w_max * k as f64 / n as f64).collect();
    let vals = grid.iter().map(|&w| j2_pi(plant, xi_s, w)).collect::<Result<Vec<_>, _>>()?;
    let i = (0..n).min_by(|&a, &b| vals[a].total_cmp(&vals[b])).unwrap_or(0);
    let (mut a, mut b) = (if i == 0 { 0.5 * grid[0] } else { grid[i - 1] }, grid[(i + 1).min(n - 1)]);
    let mut best = (grid[i], vals[i]);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        let (fc, fd) = (j2_pi(plant, xi_s, c)?, j2_pi(plant, xi_s, d)?);
        for (w, f) in [(c, fc), (d, fd)] {
            if f < best.1 {
                best = (w, f);
            }
        }
        if fc < fd {
            b = d;
        } else {
            a = c;
        }
    }
    Ok(best)
}

/// `‖S_l^ol W‖∞`, with the pole/zero pair at `s = 0` cancelled exactly (module doc).
pub fn j2_open_loop_norm(plant: &NormalizedPlant) -> Result<Peak, DesignError> {
    plant.two_mass().p_ll().series(&weight_w(plant)).cancel_origin().hinf_norm()
}

/// `J2 = ‖S_l^cl W‖∞ / ‖S_l^ol W‖∞` of any 2DoF PI/PID (eq. 22, module doc).
pub fn j2(plant: &NormalizedPlant, c: &Pid2Dof) -> Result<f64, DesignError> {
    let cl = normalized_loops(plant, c)?.sl.series(&weight_w(plant)).cancel_origin().hinf_norm()?;
    Ok(cl.gain / j2_open_loop_norm(plant)?.gain)
}

/// `J2` of the PI placed at `(ξ*, ω*)`.
pub fn j2_pi(plant: &NormalizedPlant, xi_s: f64, w_s: f64) -> Result<f64, DesignError> {
    let g = place_pi(plant, xi_s, w_s)?;
    j2(plant, &Pid2Dof::pi(g.kp, g.ki, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pid::place_pid_shifted;

    fn sec4() -> NormalizedPlant {
        NormalizedPlant::new(3.0, 0.005).unwrap()
    }

    #[test]
    fn sec4_pi_bandwidth_is_1_12_with_wp_1() {
        // 001 Sec. 4: J1 = 1.12 rad/s at ω* = 0.65 (r = 3, ξz = 0.005, ξ* = 1). Reproduced by the 1DoF PI
        // (w_p = 1) only; w_p = 0.5 and 0 give 0.604 and 0.342. Peak 1.3404 (so M_T > 1.3404 is implied).
        let p = j1_pi(&sec4(), 1.0, 0.65, 1.0, DEFAULT_M_T).unwrap();
        let j1 = p.eval.j1.unwrap();
        assert_eq!((j1 * 100.0).round(), 112.0, "{p:?}");
        assert!((j1 - 1.12105).abs() < 1e-4 && (p.eval.peak.gain - 1.34035).abs() < 1e-4, "{p:?}");
        for (wp, want) in [(0.5, 0.6036), (0.0, 0.3416)] {
            let b = j1_pi(&sec4(), 1.0, 0.65, wp, DEFAULT_M_T).unwrap().eval.j1.unwrap();
            assert!((b - want).abs() < 1e-3, "w_p = {wp}: {b}");
        }
        // Grid cross-check of bandwidth and peak.
        let l = normalized_loops(&sec4(), &Pid2Dof::pi(p.gains.kp, p.gains.ki, 1.0)).unwrap().pl;
        assert!((l.bandwidth_grid(1e-3, 1e2, 4000).unwrap().unwrap() - j1).abs() < 1e-9);
        assert!((l.peak_grid(1e-3, 1e2, 4000).unwrap().gain - p.eval.peak.gain).abs() < 1e-9);
        // With M_T = 1.1 this PI is disqualified.
        assert_eq!(j1_pi(&sec4(), 1.0, 0.65, 1.0, 1.1).unwrap().eval.j1, None);
    }

    #[test]
    fn sec4_j1_maximizer_is_near_0_65() {
        // "Maximum bandwidth J1 = 1.12 is achieved for ω* = 0.65": the exact maximizer is ω* ≈ 0.675
        // (J1 = 1.1217), with J1(0.65) = 1.1211 only 0.06 % lower; J1 rises before and falls after.
        let best = j1_argmax(&sec4(), 1.0, 1.0, DEFAULT_M_T, 40).unwrap();
        assert!((best.w_s - 0.675).abs() < 0.01, "{best:?}");
        let j = best.eval.j1.unwrap();
        assert!((j - 1.1217).abs() < 2e-4 && (j * 100.0).round() == 112.0, "{best:?}");
        let at = |w| j1_pi(&sec4(), 1.0, w, 1.0, DEFAULT_M_T).unwrap().eval.j1.unwrap();
        assert!(at(0.3) < at(0.5) && at(0.5) < at(0.65) && at(0.65) <= j && at(0.9) < j);
        // "Admissible with respect to J1 for ω* ∈ (0, 0.65]" cannot come from the peak limit M_T: the
        // peak rises to 1.3410 at the maximizer and falls again, so any M_T admitting ω* = 0.65 also
        // admits ω* = 0.9 (the range end is the J1 maximizer, where K_p(ω*) is maximal too).
        let pk = |w| j1_pi(&sec4(), 1.0, w, 1.0, DEFAULT_M_T).unwrap().eval.peak.gain;
        assert!(pk(0.9) < pk(0.65) && pk(0.65) < best.eval.peak.gain && best.eval.peak.gain < 1.3411);
        let kp = |w| place_pi(&sec4(), 1.0, w).unwrap().kp;
        assert!(kp(best.w_s) > kp(best.w_s - 0.01) && kp(best.w_s) > kp(best.w_s + 0.01));
    }

    #[test]
    fn sec4_pid_bandwidth_is_1_44_but_its_peak_exceeds_sqrt2() {
        // 001 Sec. 4: Kd = 2, τ = 0.125, ω* = 1 → J1 = 1.44 rad/s (w_p = w_d = 1).
        let c = place_pid_shifted(&sec4(), 2.0, 0.125, 1.0, 1.0, 1.0, 1.0).unwrap();
        let l = normalized_loops(&sec4(), &c).unwrap();
        let e = j1_of(&l.pl, 2.0).unwrap();
        assert_eq!((e.j1.unwrap() * 100.0).round(), 144.0, "{e:?}");
        assert!((e.peak.gain - 1.5313).abs() < 1e-3, "{e:?}");
        assert_eq!(j1_of(&l.pl, DEFAULT_M_T).unwrap().j1, None);
        // The printed gains give the same bandwidth to 2 digits.
        let lp = normalized_loops(&sec4(), &Pid2Dof { kp: 9.89, ki: 2.94, ..c }).unwrap();
        assert_eq!((lp.pl.bandwidth_3db().unwrap().unwrap() * 100.0).round(), 144.0);
        // And the PID beats the PI (1.44 > 1.12).
        assert!(e.j1.unwrap() > j1_pi(&sec4(), 1.0, 0.65, 1.0, 2.0).unwrap().eval.j1.unwrap() + 0.3);
    }

    #[test]
    fn j2_denominator_is_the_closed_loop_with_zero_gains_eq_22() {
        // The text of eq. 22: S_l^ol = S_l^cl | K_p = K_i = 0. With zero gains a_cl = s²Δ and S_l^cl = m_l s/(s²Δ):
        // the same function as P_ll, and after the exact cancellation the same H∞ norm, so J2 = 1 there.
        let p = sec4();
        let zero = Pid2Dof::pi(0.0, 0.0, 1.0);
        let sl0 = normalized_loops(&p, &zero).unwrap().sl;
        let s = nalgebra::Complex::new(0.3, 1.7);
        let pll = p.two_mass().p_ll().eval(s);
        assert!((sl0.eval(s) - pll).norm() < 1e-13 * pll.norm());
        let a = sl0.series(&weight_w(&p)).cancel_origin().hinf_norm().unwrap();
        let b = j2_open_loop_norm(&p).unwrap();
        assert!((a.gain - b.gain).abs() < 1e-10 * b.gain && (a.omega - b.omega).abs() < 1e-9, "{a:?} vs {b:?}");
        assert!((j2(&p, &zero).unwrap() - 1.0).abs() < 1e-10);
        // Fine grid with local refinement agrees with the exact norm of the lightly damped open loop (ξ = 0.015).
        let ol = p.two_mass().p_ll().series(&weight_w(&p)).cancel_origin();
        let g = ol.peak_grid(1e-2, 1e2, 2000).unwrap();
        assert!((g.gain - b.gain).abs() < 1e-7 * b.gain, "{g:?} vs {b:?}");
        // J2 of the Sec. 4 PI (ω* = 0.65): the loop damps the resonance (J2 < 1), less than at argmin J2.
        let j = j2_pi(&p, 1.0, 0.65).unwrap();
        assert!(j > 0.0 && j < 1.0 && j > j2_argmin(&p, 1.0, 40).unwrap().1, "{j}");
    }

    #[test]
    fn j2_open_loop_cancellation_and_decay() {
        // S_l^ol W = m_l/(Δ(s+r)) after the exact cancellation of s.
        let p = sec4();
        let ol = p.two_mass().p_ll().series(&weight_w(&p)).cancel_origin();
        assert_eq!((ol.num.degree(), ol.den.degree()), (2, 3));
        assert!(ol.den.coeff(0) != 0.0);
        // Open-loop peak: near the resonance ω_n = r (damping ξ = rξz = 0.015), where
        // |S_l^ol W| ≈ |m_l(ir)| / (|Δ(ir)| · |ir + r|) = |m_l(ir)| / ((r²−1) 2ξz r³ · r√2).
        let n = j2_open_loop_norm(&p).unwrap();
        let est =
            ol.num.eval_c(nalgebra::Complex::new(0.0, 3.0)).norm() / (8.0 * 2.0 * 0.005 * 27.0 * 3.0 * 2f64.sqrt());
        assert!((n.omega - 3.0).abs() < 0.05 && (n.gain / est - 1.0).abs() < 0.05, "{n:?} vs {est}");
        // J2 → 1 as ω* → 0 (the loop opens), falls steeply (Fig. 5), has a minimum, and the optimal
        // range ⟨argmin J2, argmax J1⟩ of Sec. 3 is non-empty for r = 3.
        let j: Vec<f64> = [1e-5, 1e-4, 1e-3, 1e-2].iter().map(|&w| j2_pi(&p, 1.0, w).unwrap()).collect();
        assert!((j[0] - 1.0).abs() < 0.01 && j.windows(2).all(|w| w[1] < w[0]), "{j:?}");
        let m = j2_argmin(&p, 1.0, 40).unwrap();
        assert!(m.1 < j[3] && m.0 > 0.01 && m.0 < 0.3, "{m:?}");
        let jmax = j1_argmax(&p, 1.0, 1.0, DEFAULT_M_T, 40).unwrap();
        assert!(m.0 < jmax.w_s);
        assert!((0..=20).all(|k| j2_pi(&p, 1.0, 0.05 + 0.0475 * k as f64).unwrap() < 1.0));
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(j1_pi(&sec4(), 1.0, 0.5, 1.0, f64::NAN).is_err());
        assert!(j1_pi(&sec4(), 1.0, 0.5, 1.0, 0.0).is_err());
        assert!(j1_pi(&sec4(), 1.0, 1.5, 1.0, 1.4).is_err());
        assert!(j1_pi(&sec4(), 1.0, 0.5, 2.0, 1.4).is_err());
        assert!(matches!(j1_argmax(&sec4(), 1.0, 1.0, 1.05, 20), Err(DesignError::NoSolution(_))));
    }
}
