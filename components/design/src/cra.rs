//! Controller design by characteristic-ratio assignment (CRA, 000 Sect. III, eqs. 16–46).
//!
//! # Designs of the paper
//!
//! - IP (eq. 23): `γ_1 = 2.5`, `γ_2 = 2` in eqs. 18–19 → `K_i* = 1/4`, `K_p* = 5/(4√2)` (independent of `q`;
//!   `γ_3 = 0.625/q` is left free, > 2 only for `q < 0.3125`).
//! - m-IP (eq. 41): `T_d* = K_p*/4` (eq. 39), `γ_1 = 2.5`, `γ_2 = 2` in eqs. 24–25 → `K_i* = 4/21`,
//!   `K_p* = 5√10/21`; `γ_3 = 125/(336 q)` (eq. 26) falls below 2 for `q > 125/336 ≈ 0.372`.
//! - m-IPD: `γ_1 = 2.5`, `γ_2 = γ_3 = γ_4 = 2` in eqs. 43–46, four nonlinear equations in
//!   `K_p*, K_i*, K_d*, T_d*`.
//!
//! # Method ([`assign_ratios`]: all real solutions, by reduction to one polynomial in τ)
//!
//! The characteristic coefficients `a(g)` of eqs. 11/13/14 are **affine** in the gains,
//! `a = b + A p` for the free gains `p` (fixed gains and ratio constraints such as `T_d* = x K_p*` keep this
//! affine). Targets `γ_1..γ_k` constrain `a_0..a_{k+1}`, and by [`crate::ratios`] any such coefficient vector with
//! non-zero entries is `a_i = a_0 τ^i c_i` with `τ = a_1/a_0 = K_p*/K_i*` and `c_i = 1/Π_{j<i} γ_j^{i−j}`.
//! So a solution is a pair `(τ, a_0 ≠ 0)` and `p` with
//!
//! ```text
//! [A | −v(τ)] [p; a_0] = −b,    v_i(τ) = c_i τ^i,   i = 0 … k+1     (k+2 equations, k+1 unknowns)
//! ```
//!
//! which is solvable iff `P(τ) = det[A | v(τ) | b] = Σ_i c_i det[A | e_i | b] τ^i = 0`. `P` is a polynomial of
//! degree ≤ k+1 (cofactor expansion along the `v` column), so its real roots (Sturm isolation on the Cauchy
//! bound, [`crate::sturm`] — exact in count and bounded; `τ = 0` excluded since it forces `a_1 = 0`) give **every** real solution; for each,
//! `(p, a_0)` follows from the linear system (SVD least squares with an iteration cap; a rank-deficient system, i.e. a continuum of
//! solutions, is reported as [`DesignError::Degenerate`]). Complex `τ` give complex gains, since `τ = K_p*/K_i*`.
//!
//! m-IPD in closed form: with `a_2 = 1 − q + a_0 + a_4` and `a_5 = q (a_3 − a_1)` the system reduces to
//! `c_5 u² − q c_3 u + q = 0` for `u = τ²`, i.e. for the standard targets `u² − 200 q u + 2500 q = 0`,
//! `u = 100 q ± 50 √(4q² − q)` — real iff `q ≥ 1/4` — and `τ = ±√u`, at most four real solutions; then
//! `K_i* = (1 − q)/(c_2 u − 1 − c_4 u²)`, `K_p* = K_i* τ`, `K_d* = K_i* c_4 u² − q`, `T_d* = K_i* τ (c_3 u − 1)`.
//! `K_d* = 0` at `u = (c_5 − c_4)/(c_5 c_2 − c_4 c_3) = 95/6`, i.e. `q = c_4 u²/(c_2 u − 1) = 361/960 ≈ 0.3760`;
//! `K_d* < 0` for all larger `q` (000 Fig. 10).
//!
//! # Admissibility and selection
//!
//! A candidate is admissible when `K_p*, K_i* > 0`, `T_d* > 0` (m-IP, m-IPD), `q + K_d* > 0` (m-IPD) and the
//! closed loop is Routh–Hurwitz stable. All candidates with the same targets share the same pole pattern
//! scaled by `1/τ`, so among admissible ones the **smallest `τ = K_p*/K_i*`** (the fastest loop) is selected.
//! For m-IPD this is the `u₋ = 100q − 50√(4q² − q)` branch, the only admissible one for `q > q* ≈ 0.3217` and the
//! branch of 000 Fig. 10 (negative `K_d*` at large `q`). For `1/4 ≤ q < 0.3217` the slower `u₊` branch is also
//! admissible, with a larger `K_i*` but a 1.5–1.6× slower `τ`, a large positive `K_d*` and a large `T_d*`;
//! "largest `K_i*`" would pick it, which is why the rule is by `τ`. The end of that second branch:
//! `K_i* = (1 − q)/(c_2 u − 1 − c_4 u²)` has a pole where `0.008 u² − 0.4 u + 1 = 0`, i.e. `u* = 25(1 + 2/√5)`,
//! reached by `u₊` at `q* = u*²/(200 u* − 2500) = 0.32171…`; beyond it `K_i* < 0` on `u₊`.

use crate::error::{finite, positive, DesignError};
use crate::loops::{characteristic, ClosedLoop, Controller};
use crate::normalize::{check_q, Gain, Gains};
use crate::poly::Poly;
use crate::ratios::{characteristic_ratios, ratio_shape};
use crate::sturm::{real_roots_in, root_bound};
pub use crate::types::{Candidate, Rejection};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use torsion_core::Num;

/// Iteration cap of the SVD used in [`assign_ratios`].
const SVD_MAX_ITER: usize = 1000;

/// IP targets `γ_1, γ_2` (eq. 23).
pub const IP_TARGETS: [f64; 2] = [2.5, 2.0];
/// m-IP targets `γ_1, γ_2` with `T_d* = K_p*/4` (eq. 41).
pub const MIP_TARGETS: [f64; 2] = [2.5, 2.0];
/// m-IPD targets `γ_1..γ_4` (Sect. III-C).
pub const MIPD_TARGETS: [f64; 4] = [2.5, 2.0, 2.0, 2.0];

/// A constraint on a gain in [`assign_ratios`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Fix {
    /// `gain = value`.
    Value(Gain, f64),
    /// `gain = k · of` (e.g. eq. 39: `T_d* = K_p*/4` is `Ratio { gain: Td, of: Kp, k: 0.25 }`).
    Ratio {
        /// The constrained gain.
        gain: Gain,
        /// The gain it is proportional to.
        of: Gain,
        /// The factor.
        k: f64,
    },
}

impl Controller {
    /// The design of 000 for this kind at inertia ratio `q`: [`design_ip`] (eq. 23), [`design_mip`] (eq. 41)
    /// or [`design_mipd`] (Sect. III-C).
    pub fn design(self, q: f64) -> Result<Design, DesignError> {
        match self {
            Controller::Ip => design_ip(q),
            Controller::Mip => design_mip(q),
            Controller::Mipd => design_mipd(q),
        }
    }
}

/// A selected design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    /// The controller kind.
    pub controller: Controller,
    /// Inertia ratio `q = Jm/(Jm+Jl)` (eq. 5).
    pub q: f64,
    /// Normalized gains of the selected candidate.
    pub gains: Gains,
    /// `τ = K_p*/K_i*` of the selected candidate.
    pub tau: f64,
    /// `γ_1..γ_{n−1}` of the closed loop.
    pub ratios: Vec<f64>,
    /// Every real solution (sorted by τ), including the selected one.
    pub candidates: Vec<Candidate>,
}

impl Design {
    /// The selected closed loop (characteristic polynomial, ratios, Routh, transfer functions).
    pub fn closed_loop(&self) -> ClosedLoop {
        ClosedLoop { controller: self.controller, q: self.q, gains: self.gains }
    }
    /// `true` when the selected `K_d* < 0`: positive feedback of the D signal, the m-IPD case of 000 Fig. 10
    /// (all `q > 361/960 ≈ 0.376` with the standard targets). Always `false` for IP and m-IP.
    pub fn kd_negative(&self) -> bool {
        self.gains.kd < 0.0
    }
}

/// IP design of eq. 23 (`γ_1 = 2.5`, `γ_2 = 2`).
pub fn design_ip(q: f64) -> Result<Design, DesignError> {
    design(Controller::Ip, q, &IP_TARGETS, &[])
}

/// m-IP design of eq. 41 (`T_d* = K_p*/4`, `γ_1 = 2.5`, `γ_2 = 2`).
pub fn design_mip(q: f64) -> Result<Design, DesignError> {
    design(Controller::Mip, q, &MIP_TARGETS, &[Fix::Ratio { gain: Gain::Td, of: Gain::Kp, k: 0.25 }])
}

/// m-IPD design (`γ_1 = 2.5`, `γ_2 = γ_3 = γ_4 = 2` in eqs. 43–46); real solutions exist for `q ≥ 1/4`.
pub fn design_mipd(q: f64) -> Result<Design, DesignError> {
    design(Controller::Mipd, q, &MIPD_TARGETS, &[])
}

/// [`assign_ratios`] followed by the selection rule (admissible, smallest `τ`).
pub fn design(controller: Controller, q: f64, targets: &[f64], fixed: &[Fix]) -> Result<Design, DesignError> {
    let candidates = assign_ratios(controller, q, targets, fixed)?;
    let best = candidates
        .iter()
        .filter(|c| c.rejection.is_none())
        .min_by(|a, b| a.tau.total_cmp(&b.tau))
        .cloned()
        .ok_or_else(|| DesignError::NoAdmissibleSolution { controller, q, candidates: candidates.clone() })?;
    Ok(Design { controller, q, gains: best.gains, tau: best.tau, ratios: best.ratios, candidates })
}

/// Every real solution of `γ_i = targets[i−1]`, `i = 1..k`, for the free gains of `controller` (its gains minus
/// `fixed`; their number must be `k ≤ n − 1`), sorted by `τ`, each with its admissibility. Method: module docs.
pub fn assign_ratios(
    controller: Controller,
    q: f64,
    targets: &[f64],
    fixed: &[Fix],
) -> Result<Vec<Candidate>, DesignError> {
    check_q(q)?;
    for &t in targets {
        positive("γ target", t)?;
    }
    let param = Param::new(controller, fixed)?;
    let k = targets.len();
    let max = controller.order() - 1;
    if k != param.free.len() || k == 0 || k > max {
        return Err(DesignError::TargetCount { controller, targets: k, free: param.free.len(), max });
    }
    // a = b + A p on rows a_0..a_{k+1}.
    let rows = k + 2;
    let coeffs = |p: &[f64]| {
        let c = characteristic(controller, q, &param.gains(p));
        (0..rows).map(|i| c.coeff(i)).collect::<Vec<_>>()
    };
    let b = DVector::from_vec(coeffs(&vec![0.0; k]));
    let mut a = DMatrix::<f64>::zeros(rows, k);
    for l in 0..k {
        let mut e = vec![0.0; k];
        e[l] = 1.0;
        let col = DVector::from_vec(coeffs(&e)) - &b;
        a.set_column(l, &col);
    }
    let shape = ratio_shape(targets);
    let taus = tau_roots(&a, &b, &shape)?;
    let mut out = Vec::new();
    for tau in taus {
        let v = DVector::from_iterator(rows, (0..rows).map(|i| shape[i] * tau.powi(i as i32)));
        let mut m = DMatrix::<f64>::zeros(rows, k + 1);
        m.view_mut((0, 0), (rows, k)).copy_from(&a);
        m.set_column(k, &(-v));
        let svd = m.clone().try_svd(true, true, f64::EPSILON, SVD_MAX_ITER).ok_or(DesignError::NotConverged {
            method: "SVD of the ratio-assignment system",
            iterations: SVD_MAX_ITER,
            detail: format!("{controller} at q = {}, τ = {}", Num(q), Num(tau)),
        })?;
        let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
        if !(smin > 1e-11 * smax) {
            return Err(DesignError::Degenerate {
                reason: format!(
                    "at τ = {} the ratio equations have a continuum of solutions (σ_min/σ_max = {})",
                    Num(tau),
                    Num(smin / smax)
                ),
            });
        }
        let x = match svd.solve(&(-&b), 0.0) {
            Ok(x) => x,
            Err(e) => return Err(DesignError::Degenerate { reason: e.to_string() }),
        };
        if x[k] == 0.0 || !x.iter().all(|z| z.is_finite()) {
            continue;
        }
        let gains = param.gains(&x.as_slice()[..k]);
        let c = characteristic(controller, q, &gains);
        let Ok(ratios) = characteristic_ratios(&c) else { continue };
        if targets.iter().zip(&ratios).any(|(t, g)| !((g - t).abs() <= 1e-8 * t)) {
            continue; // not a solution (root of P lost to rounding)
        }
        let rejection = admissibility(controller, q, &gains, &c);
        out.push(Candidate { gains, tau, ratios, rejection });
    }
    Ok(out)
}

/// `[a, b, …]` with each number through [`Num`] (for messages).
fn nums(x: &[f64]) -> String {
    format!("[{}]", x.iter().map(|&v| Num(v).to_string()).collect::<Vec<_>>().join(", "))
}

/// The admissibility conditions of the module docs, first violated one.
fn admissibility(controller: Controller, q: f64, g: &Gains, c: &Poly) -> Option<Rejection> {
    let mut checks = vec![("K_p*", g.kp), ("K_i*", g.ki)];
    if controller.has(Gain::Td) {
        checks.push(("T_d*", g.td));
    }
    if controller.has(Gain::Kd) {
        checks.push(("q + K_d*", q + g.kd));
    }
    if let Some(&(name, value)) = checks.iter().find(|(_, v)| !(*v > 0.0)) {
        return Some(Rejection::NonPositive { name, value });
    }
    c.routh().err().map(Rejection::Unstable)
}

/// Distinct real non-zero roots of `P(τ) = Σ_i c_i det[A | e_i | b] τ^i`, ascending (Sturm isolation).
fn tau_roots(a: &DMatrix<f64>, b: &DVector<f64>, shape: &[f64]) -> Result<Vec<f64>, DesignError> {
    let (rows, k) = a.shape();
    let mut pc = vec![0.0; rows];
    for (i, p) in pc.iter_mut().enumerate() {
        let mut m = DMatrix::<f64>::zeros(rows, rows);
        m.view_mut((0, 0), (rows, k)).copy_from(a);
        m[(i, k)] = 1.0;
        m.set_column(k + 1, b);
        *p = shape[i] * m.determinant();
    }
    let scale = pc.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    if !(scale > 0.0) || !scale.is_finite() {
        return Err(DesignError::Degenerate {
            reason: format!("the τ polynomial is identically zero: {}", nums(&pc))
        });
    }
    for x in pc.iter_mut() {
        if x.abs() <= 1e-12 * scale {
            *x = 0.0;
        }
    }
    let lowest = pc.iter().position(|&x| x != 0.0).unwrap_or(0);
    let p = Poly::new(&pc[lowest..]); // τ = 0 roots removed
    if p.degree() == 0 {
        return Ok(Vec::new());
    }
    // Every real root lies in (−B, B) (Cauchy bound); Sturm isolation is exact in count and bounded.
    let bound = root_bound(&p);
    Ok(real_roots_in(&p, -bound, bound)?.into_iter().filter(|t| t.is_finite() && *t != 0.0).collect())
}

/// Free gains of a controller under fixes: `gains(p)` maps the free values `p` to all gains (affine).
struct Param {
    free: Vec<Gain>,
    values: Vec<(Gain, f64)>,
    ratios: Vec<(Gain, Gain, f64)>,
}

impl Param {
    fn new(controller: Controller, fixed: &[Fix]) -> Result<Self, DesignError> {
        let (mut values, mut ratios) = (Vec::new(), Vec::new());
        let mut seen: Vec<Gain> = Vec::new();
        for f in fixed {
            let (gain, others, value) = match *f {
                Fix::Value(g, v) => (g, None, finite(g.name(), v)?),
                Fix::Ratio { gain, of, k } => (gain, Some(of), finite("fix ratio k", k)?),
            };
            for g in std::iter::once(gain).chain(others) {
                if !controller.has(g) {
                    return Err(DesignError::GainNotInController { controller, gain: g, value });
                }
            }
            if seen.contains(&gain) {
                return Err(DesignError::FixConflict { gain });
            }
            seen.push(gain);
            match others {
                None => values.push((gain, value)),
                Some(of) => ratios.push((gain, of, value)),
            }
        }
        for &(gain, of, _) in &ratios {
            if ratios.iter().any(|r| r.0 == of) {
                return Err(DesignError::FixConflict { gain });
            }
        }
        let free = controller.gains().iter().copied().filter(|g| !seen.contains(g)).collect();
        Ok(Param { free, values, ratios })
    }
    fn gains(&self, p: &[f64]) -> Gains {
        let mut g = Gains::default();
        for (&k, &v) in self.free.iter().zip(p) {
            g.set(k, v);
        }
        for &(k, v) in &self.values {
            g.set(k, v);
        }
        for &(k, of, r) in &self.ratios {
            g.set(k, r * g.get(of));
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    /// Independent closed form of the m-IPD solutions (module docs): `u = 100q ± 50√(4q²−q)`, `τ = ±√u`.
    fn mipd_closed_form(q: f64) -> Vec<Gains> {
        let (c2, c3, c4) = (0.4, 0.08, 0.008);
        let disc = 4.0 * q * q - q;
        if disc < 0.0 {
            return vec![];
        }
        let mut out = vec![];
        for u in [100.0 * q - 50.0 * disc.sqrt(), 100.0 * q + 50.0 * disc.sqrt()] {
            let ki = (1.0 - q) / (c2 * u - 1.0 - c4 * u * u);
            for tau in [-u.sqrt(), u.sqrt()] {
                out.push(Gains { kp: ki * tau, ki, kd: ki * c4 * u * u - q, td: ki * tau * (c3 * u - 1.0) });
            }
        }
        out
    }

    #[test]
    fn ip_design_is_eq_23_with_gamma_2_5_and_2() {
        for q in [0.1, 0.25, 1.0 / 3.0, 0.6] {
            let d = design_ip(q).unwrap();
            assert!(rel(d.gains.ki, 0.25) < 1e-14, "{q}: {}", d.gains.ki); // eq. 23
            assert!(rel(d.gains.kp, 5.0 / (4.0 * 2f64.sqrt())) < 1e-14, "{q}: {}", d.gains.kp);
            assert!(rel(d.ratios[0], 2.5) < 1e-14 && rel(d.ratios[1], 2.0) < 1e-14, "{:?}", d.ratios);
            // γ_3 = K_p²/(q(1+K_i)) (eq. 20) = 0.625/q.
            assert!(rel(d.ratios[2], 0.625 / q) < 1e-13);
        }
        // The exact printed gains give γ_1 = 2.5, γ_2 = 2 (eqs. 18, 19).
        let cl = ClosedLoop::new(
            Controller::Ip,
            0.2,
            Gains { kp: 5.0 / (4.0 * 2f64.sqrt()), ki: 0.25, ..Default::default() },
        )
        .unwrap();
        let g = cl.ratios().unwrap();
        assert!(rel(g[0], 2.5) < 1e-15 && rel(g[1], 2.0) < 1e-15, "{g:?}");
    }

    /// All `γ_i = a_i²/(a_{i−1} a_{i+1}) > 2` (eq. 16) for ascending coefficients `a`, allocation-free.
    fn all_gt_2(a: &[f64]) -> bool {
        a.windows(3).all(|w| w[1] * w[1] > 2.0 * w[0] * w[2])
    }

    /// γ_i > 2 for all i (eqs. 18–20) on a dense (K_i*, K_p*) grid; coefficients of eq. 11 (which equals the
    /// multiplied-out loop: `loops::derived_polynomials_equal_printed_eqs_11_13_14`).
    fn ip_region_nonempty(q: f64) -> bool {
        let n = 600;
        (1..n).any(|i| {
            let ki = i as f64 / n as f64; // (0, 1)
            (1..2 * n).any(|j| {
                let kp = j as f64 / n as f64; // (0, 2)
                all_gt_2(&[ki, kp, 1.0 + ki, kp, q])
            })
        })
    }

    #[test]
    fn ip_gamma_gt_2_region_vanishes_above_one_third_eq_22_fig_3() {
        assert!(ip_region_nonempty(0.3));
        assert!(!ip_region_nonempty(0.34));
        // Fig. 3: the γ_1 = 2 curve K_p = √(2 K_i (1+K_i)) meets γ_2 = 2 at (1/3, √(8/9)): bisection on γ_2 − 2
        // along the γ_1 = 2 curve, γ_2 from the generic ratios of eq. 11.
        let g2 = |ki: f64| {
            let kp = (2.0 * ki * (1.0 + ki)).sqrt();
            let c = characteristic(Controller::Ip, 0.2, &Gains { kp, ki, ..Default::default() });
            characteristic_ratios(&c).unwrap()[1] - 2.0
        };
        let (mut lo, mut hi) = (0.1, 0.9);
        assert!(g2(lo) > 0.0 && g2(hi) < 0.0);
        for _ in 0..100 {
            let m = 0.5 * (lo + hi);
            if g2(m) > 0.0 {
                lo = m
            } else {
                hi = m
            }
        }
        assert!((lo - 1.0 / 3.0).abs() < 1e-12, "{lo}");
        assert!(((2.0 * lo * (1.0 + lo)).sqrt() - (8.0f64 / 9.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn ip_gammas_reproduced_by_general_entry_point() {
        // assign_ratios with (γ_1, γ_2) targets gives a single real solution with τ > 0, the eq. 23 one; a
        // γ_1 = γ_2 = γ_3 = 2 request for 2 gains is a count error.
        let c = assign_ratios(Controller::Ip, 0.3, &[2.5, 2.0], &[]).unwrap();
        let pos: Vec<_> = c.iter().filter(|c| c.tau > 0.0).collect();
        assert_eq!(pos.len(), 1);
        assert!(rel(pos[0].gains.ki, 0.25) < 1e-14);
        assert!(matches!(
            assign_ratios(Controller::Ip, 0.3, &[2.0, 2.0, 2.0], &[]),
            Err(DesignError::TargetCount { targets: 3, free: 2, .. })
        ));
    }

    #[test]
    fn mip_design_is_eq_41() {
        for q in [1.0 / 3.0, 0.5, 0.7] {
            let d = design_mip(q).unwrap();
            let g = d.gains;
            assert!(rel(g.ki, 4.0 / 21.0) < 1e-14, "{}", g.ki); // eq. 41
            assert!(rel(g.kp, 5.0 * 10f64.sqrt() / 21.0) < 1e-14, "{}", g.kp);
            assert!(rel(g.td, g.kp / 4.0) < 1e-15); // eq. 39
            assert!(rel(d.ratios[0], 2.5) < 1e-13 && rel(d.ratios[1], 2.0) < 1e-13, "{:?}", d.ratios);
            // eq. 42: K_p* − T_d* K_i* = (5√10/21)(1 − 1/21) > 0, hence stable.
            assert!(rel(g.kp - g.td * g.ki, 5.0 * 10f64.sqrt() / 21.0 * (1.0 - 0.25 * 4.0 / 21.0)) < 1e-14);
            assert_eq!(ClosedLoop::new(Controller::Mip, q, g).unwrap().stability(), Ok(()));
        }
    }

    #[test]
    fn mip_all_gamma_gt_2_needs_q_below_25_64_eq_40() {
        // With T_d* = K_p*/4 (eq. 39), γ_1..γ_4 > 2 (eqs. 24–27, ratios of eq. 13) is possible at
        // q = 0.385 but not at the bound 25/64 of eq. 40 (the supremum, approached as K_i* → 1/4).
        let region = |q: f64| {
            let n = 600;
            (1..n).any(|i| {
                let ki = 0.3 * i as f64 / n as f64;
                (1..2 * n).any(|j| {
                    let kp = j as f64 / n as f64;
                    let td = kp / 4.0; // eq. 13 coefficients, ascending
                    all_gt_2(&[ki, kp, 1.0 + ki, td + kp, q, q * td])
                })
            })
        };
        assert!(region(0.385));
        assert!(!region(25.0 / 64.0));
    }

    #[test]
    fn mip_gamma3_crosses_2_at_q_0_372_fig_7() {
        // Bisection on γ_3(q) − 2 with the generic ratios of the designed loop; analytic value 125/336.
        let g3 = |q: f64| design_mip(q).unwrap().ratios[2] - 2.0;
        let (mut lo, mut hi) = (0.3, 0.5);
        assert!(g3(lo) > 0.0 && g3(hi) < 0.0);
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if g3(m) > 0.0 {
                lo = m
            } else {
                hi = m
            }
        }
        assert!((lo - 125.0 / 336.0).abs() < 1e-12, "{lo}");
        assert!((lo - 0.372).abs() < 5e-4, "printed 0.372 vs {lo}"); // Sect. III-B text
    }

    #[test]
    fn mipd_solutions_hit_all_four_targets_and_match_the_closed_form() {
        for i in 1..100 {
            let q = i as f64 / 100.0;
            let c = assign_ratios(Controller::Mipd, q, &MIPD_TARGETS, &[]).unwrap();
            let mut want = mipd_closed_form(q);
            // q = 1/4: 4q² − q = 0, a double root u = 25 (τ = ±5) — one distinct solution per sign, and τ of
            // a double root of P(τ) is only determined to ≈ √ε.
            want.sort_by(|a, b| a.kp.total_cmp(&b.kp));
            want.dedup_by(|a, b| (a.kp - b.kp).abs() < 1e-12 && (a.kd - b.kd).abs() < 1e-12);
            let tol = if q == 0.25 { 1e-7 } else { 1e-10 };
            assert_eq!(c.len(), want.len(), "q = {q}: {c:?}");
            assert_eq!(c.is_empty(), q < 0.25, "q = {q}"); // real iff 4q² ≥ q
            for s in &c {
                for (g, t) in s.ratios.iter().zip(MIPD_TARGETS) {
                    assert!((g - t).abs() < 1e-10, "q = {q}: γ = {:?}", s.ratios);
                    // eqs. 43–46
                }
                let m = want
                    .iter()
                    .map(|w| Gain::ALL.iter().map(|&k| (w.get(k) - s.gains.get(k)).abs()).fold(0.0, f64::max))
                    .fold(f64::INFINITY, f64::min);
                assert!(m < tol, "q = {q}: {} not in the closed form", s.gains);
            }
            if q >= 0.25 {
                let d = design_mipd(q).unwrap();
                assert_eq!(ClosedLoop::new(Controller::Mipd, q, d.gains).unwrap().stability(), Ok(()));
                let n_adm = c.iter().filter(|c| c.rejection.is_none()).count();
                // q = 1/4: the two branches coincide (double root u = 25). The u₊ branch loses admissibility at
                // q* = u*²/(200u* − 2500), u* = 25(1 + 2/√5) (module docs) where K_i* passes through a pole.
                let u = 25.0 * (1.0 + 2.0 / 5f64.sqrt());
                let q_star = u * u / (200.0 * u - 2500.0);
                assert!((q_star - 0.3217).abs() < 5e-5);
                let want_adm = if q == 0.25 || q > q_star { 1 } else { 2 };
                assert_eq!(n_adm, want_adm, "q = {q}");
            }
        }
    }

    /// Damped Newton on the four ratio equations (eqs. 43–46) in the gains, finite-difference Jacobian.
    fn newton_mipd(q: f64, mut g: [f64; 4]) -> Option<[f64; 4]> {
        let f = |g: &[f64; 4]| -> Option<[f64; 4]> {
            let c = characteristic(Controller::Mipd, q, &Gains { kp: g[0], ki: g[1], kd: g[2], td: g[3] });
            let r = characteristic_ratios(&c).ok()?;
            let out = [r[0] - 2.5, r[1] - 2.0, r[2] - 2.0, r[3] - 2.0];
            out.iter().all(|x| x.is_finite()).then_some(out)
        };
        let norm = |v: &[f64; 4]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut fx = f(&g)?;
        for _ in 0..200 {
            if norm(&fx) < 1e-13 {
                return Some(g);
            }
            let mut j = DMatrix::<f64>::zeros(4, 4);
            for c in 0..4 {
                let h = 1e-7 * g[c].abs().max(1e-3);
                let (mut gp, mut gm) = (g, g);
                gp[c] += h;
                gm[c] -= h;
                let (fp, fm) = (f(&gp)?, f(&gm)?);
                for r in 0..4 {
                    j[(r, c)] = (fp[r] - fm[r]) / (2.0 * h);
                }
            }
            let dx = j.lu().solve(&DVector::from_row_slice(&fx))?;
            let mut t = 1.0;
            loop {
                let mut gn = g;
                for c in 0..4 {
                    gn[c] -= t * dx[c];
                }
                if let Some(fnew) = f(&gn) {
                    if norm(&fnew) < norm(&fx) {
                        g = gn;
                        fx = fnew;
                        break;
                    }
                }
                t *= 0.5;
                if t < 1e-6 {
                    return None;
                }
            }
        }
        None
    }

    #[test]
    fn multistart_newton_finds_no_solution_outside_the_reduction() {
        // Completeness check: every solution found by Newton from a grid of starts is one of the candidates.
        for q in [0.3, 0.7] {
            let cands = assign_ratios(Controller::Mipd, q, &MIPD_TARGETS, &[]).unwrap();
            let mut found = vec![false; cands.len()];
            // The γ_i are invariant under (K_p*, T_d*) → (−K_p*, −T_d*) (odd coefficients flip sign, eq. 14), so
            // the start grid is symmetric in K_p*, T_d*: the τ < 0 mirror candidates are reached as well.
            for &kp in &[-1.5, -0.3, 0.3, 1.5] {
                for &ki in &[-0.5, 0.05, 0.4] {
                    for &kd in &[-2.0, -0.4, 0.5, 5.0] {
                        for &td in &[-5.0, -0.5, -0.05, 0.05, 0.5, 5.0] {
                            let Some(g) = newton_mipd(q, [kp, ki, kd, td]) else { continue };
                            let idx = cands.iter().position(|c| {
                                (c.gains.kp - g[0]).abs() < 1e-8 * c.gains.kp.abs().max(1.0)
                                    && (c.gains.ki - g[1]).abs() < 1e-8
                                    && (c.gains.kd - g[2]).abs() < 1e-7 * c.gains.kd.abs().max(1.0)
                                    && (c.gains.td - g[3]).abs() < 1e-7 * c.gains.td.abs().max(1.0)
                            });
                            let Some(i) = idx else { panic!("q = {q}: Newton found {g:?}, not a candidate {cands:?}") };
                            found[i] = true;
                        }
                    }
                }
            }
            assert!(found.iter().all(|&f| f), "q = {q}: candidates not reached by Newton: {found:?}");
        }
    }

    #[test]
    fn mipd_kd_negative_for_large_q_fig_10() {
        for q in [0.7, 0.7964, 0.9] {
            let d = design_mipd(q).unwrap();
            assert!(d.kd_negative() && q + d.gains.kd > 0.0, "q = {q}: {}", d.gains);
            assert_eq!(d.closed_loop().stability(), Ok(()));
        }
        assert!(!design_mipd(0.3).unwrap().kd_negative());
        assert!(!design_mip(0.7).unwrap().kd_negative() && !design_ip(0.7).unwrap().kd_negative());
        // Sign change of K_d* on the selected branch by bisection; analytic value 361/960 (module docs).
        let kd = |q: f64| design_mipd(q).unwrap().gains.kd;
        let (mut lo, mut hi) = (0.26, 0.6);
        assert!(kd(lo) > 0.0 && kd(hi) < 0.0);
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if kd(m) > 0.0 {
                lo = m
            } else {
                hi = m
            }
        }
        assert!((lo - 361.0 / 960.0).abs() < 1e-10, "{lo}");
    }

    #[test]
    fn selection_rule_picks_the_fastest_admissible_branch() {
        let d = design_mipd(0.28).unwrap();
        let adm: Vec<_> = d.candidates.iter().filter(|c| c.rejection.is_none()).collect();
        assert_eq!(adm.len(), 2);
        assert_eq!(d.tau, adm.iter().map(|c| c.tau).fold(f64::INFINITY, f64::min));
        // Both admissible loops have the same pole pattern scaled by 1/τ.
        let poles = |g: &Gains, tau: f64| {
            let mut p: Vec<_> =
                characteristic(Controller::Mipd, 0.28, g).roots().unwrap().iter().map(|z| z * tau).collect();
            p.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
            p
        };
        let (p0, p1) = (poles(&adm[0].gains, adm[0].tau), poles(&adm[1].gains, adm[1].tau));
        for (a, b) in p0.iter().zip(&p1) {
            assert!((a - b).norm() < 1e-8, "{a} vs {b}");
        }
    }

    #[test]
    fn bad_inputs_give_errors() {
        for q in [0.0, 1.0, -0.1, 1.5, f64::NAN, f64::INFINITY] {
            for f in [design_ip, design_mip, design_mipd] {
                assert!(matches!(f(q), Err(DesignError::QOutOfRange { .. })), "{q}");
            }
        }
        let e = design_mipd(0.2).unwrap_err();
        assert!(matches!(&e, DesignError::NoAdmissibleSolution { candidates, .. } if candidates.is_empty()));
        assert!(e.to_string().contains("q = 0.2"), "{e}");
        // All-2 targets with a fixed positive K_d* large enough to destabilize: candidates listed in the error.
        let e = design(Controller::Mipd, 0.5, &[2.5, 2.0, 2.0], &[Fix::Value(Gain::Td, -0.1)]);
        match e {
            Err(DesignError::NoAdmissibleSolution { candidates, .. }) => {
                assert!(!candidates.is_empty());
                assert!(candidates.iter().all(|c| c.rejection.is_some()));
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            assign_ratios(Controller::Mip, 0.5, &[2.5, -2.0], &[Fix::Value(Gain::Td, 0.1)]),
            Err(DesignError::NonPositive { name: "γ target", .. })
        ));
        assert!(matches!(
            assign_ratios(Controller::Ip, 0.5, &[2.5], &[Fix::Value(Gain::Td, 0.1)]),
            Err(DesignError::GainNotInController { gain: Gain::Td, .. })
        ));
        assert!(matches!(
            assign_ratios(Controller::Mip, 0.5, &[2.5], &[Fix::Value(Gain::Td, 0.1), Fix::Value(Gain::Td, 0.2)]),
            Err(DesignError::FixConflict { gain: Gain::Td })
        ));
        assert!(matches!(
            assign_ratios(Controller::Mip, 0.5, &[2.5], &[Fix::Value(Gain::Td, f64::NAN)]),
            Err(DesignError::NonFinite { .. })
        ));
    }
}
