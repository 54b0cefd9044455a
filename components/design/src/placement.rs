//! Partial pole placement of the 2DoF PI for the normalized plant (001 eqs. 15–20).
//!
//! # Direct solve (used by the design)
//! The PI loop `a_cl(s) = s² d₂(s) + N(s)(K_p s + K_i)` (eqs. 13–14) is affine in `(K_p, K_i)`. The
//! assigned pair `q(s) = s² + 2ξ* ω* s + ω*²` divides `a_cl` iff the remainder vanishes:
//!
//! ```text
//! rem(s² d₂, q) + K_p rem(s N, q) + K_i rem(N, q) = 0     (2 linear equations: coefficients of s¹, s⁰)
//! ```
//!
//! and then `a_cl = q(s)(s² + c₁ s + c₀)`, the second pole pair `(s + p₃)(s + p₄)` of eq. 15
//! (`c₁ = p₃ + p₄`, `c₀ = p₃ p₄`). [`place_pair`] solves this for any loop affine in the two gains
//! (also the PID with filter, [`crate::pid`]).
//!
//! # Printed closed form (eq. 16)
//! `K_p = num_p/den_{p,i}`, `K_i = num_i/den_{p,i}` with
//! ```text
//! num_p = 2ξ*ω*⁵ + (2ξ_z(1−r²) − 8ξ_zξ*²)ω*⁴ + (8ξ*³ + 8ξ_z²ξ*r² − 4ξ*)ω*³ − 8ξ*²ξ_z r² ω*² + 2ξ*r² ω*
//! num_i = ω*² {ω*⁴ − 4ξ*ξ_z ω*³ + (4ξ_z²r² − r² + 4ξ*² − 1)ω*² − 4ξ*ξ_z r² ω* + r²}
//! den   = ω*⁴ − 4ξ*ξ_z ω*³ − (2 − 4ξ_z² − 4ξ*²)ω*² − 4ξ*ξ_z ω* + 1
//! ```
//! It agrees with the direct solve to rounding (tests). Near `ω* = 0`: `K_p ≈ 2ξ*r² ω*`,
//! `K_i ≈ r² ω*²`, so `∂²K_i/∂ω*² = 2r²` at 0 — eq. 20 prints `2r` (a misprint; tests).
//!
//! # Admissible range (Sec. 3)
//! `ω*_max` = the first root in `(0, 1]` of `num_p/ω*`, `num_i/ω*²` (Sturm chains,
//! [`crate::sturm`]); the denominator's first root in `(0, 1]` is checked as well (the paper shows
//! `den > 0` except for `ξ* = ξ_z`, where it vanishes at `ω* = 1`). Without any root, `ω*_max = 1`,
//! the bound of the normalized bandwidth.
//!
//! # Stability (eqs. 17–18)
//! Leading principal minors of the Hurwitz matrix `H_ij = a_{n−2j+i}` ([`hurwitz_minors`]); eq. 17
//! prints the last row as `[0 0 0 K_i]` instead of `[0 1 a₂ a₀]`, which leaves `|H₄| = K_i |H₃|`
//! unchanged. The printed `|H₂|`, `|H₃|` of eq. 18 are [`printed_minors`].
//!
//! # Denominator roots (eq. 19)
//! `den` is palindromic: with `y = ω* + 1/ω*`, `y² − 4ξ*ξ_z y + 4(ξ*² + ξ_z² − 1) = 0`, so
//! `y = 2(ξ*ξ_z ± √u)`, `u = (ξ*² − 1)(ξ_z² − 1)`, and `ω* = y/2 ± √(y²/4 − 1)`:
//! ```text
//! ω*_{1,2} = ξ*ξ_z + √u ± √(2ξ*²ξ_z² + 2ξ*ξ_z√u − ξ_z² − ξ*²)   (eq. 19 prints 2ξ*ξ_z² for 2ξ*²ξ_z²)
//! ω*_{3,4} = ξ*ξ_z − √u ± √(2ξ*²ξ_z² − 2ξ*ξ_z√u − ξ_z² − ξ*²)
//! ```
//! The printed form is exact only for `ξ* = 1` ([`den_roots`] with `printed = true`).

use crate::error::DesignError;
use crate::poly::Poly;
use crate::sturm::{deflate_origin, first_root_in};
use crate::twomass::NormalizedPlant;
use nalgebra::{Complex, DMatrix};
use serde::{Deserialize, Serialize};
use torsion_core::Num;

/// A PI placement: gains and the unassigned factor `s² + c₁ s + c₀` of `a_cl`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PiPlacement {
    /// Normalized `K_p`.
    pub kp: f64,
    /// Normalized `K_i`.
    pub ki: f64,
    /// `c₁ = p₃ + p₄` of the second pole pair (eq. 15).
    pub c1: f64,
    /// `c₀ = p₃ p₄` of the second pole pair (eq. 15).
    pub c0: f64,
}

/// What bounds the admissible range `ω* ∈ (0, ω*_max]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Limit {
    /// First root of `num_p` (`K_p` changes sign).
    NumP,
    /// First root of `num_i` (`K_i` changes sign).
    NumI,
    /// First root of `den_{p,i}` (only for `ξ* = ξ_z`).
    Den,
    /// No root in `(0, 1]`: the normalized bandwidth bound `ω* ≤ 1`.
    Bound,
}

/// The admissible range of eq. 16 and the first roots found in `(0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OmegaMax {
    /// `ω*_max`, the upper end of the admissible range.
    pub w_max: f64,
    /// What sets `ω*_max`.
    pub limit: Limit,
    /// First root of `num_p/ω*` in `(0, 1]`.
    pub root_num_p: Option<f64>,
    /// First root of `num_i/ω*²` in `(0, 1]`.
    pub root_num_i: Option<f64>,
    /// First root of `den_{p,i}` in `(0, 1]`.
    pub root_den: Option<f64>,
}

/// `ξ* > 0`, finite.
pub fn check_xi_star(xi_s: f64) -> Result<f64, DesignError> {
    if xi_s.is_finite() && xi_s > 0.0 {
        Ok(xi_s)
    } else {
        Err(DesignError::out_of_range("xi_star", xi_s, "finite and > 0"))
    }
}

/// `ω* ∈ (0, 1]` (001 Sec. 3: the admissible interval of the normalized plant).
pub fn check_omega_star(w_s: f64) -> Result<f64, DesignError> {
    if w_s.is_finite() && w_s > 0.0 && w_s <= 1.0 {
        Ok(w_s)
    } else {
        Err(DesignError::out_of_range("omega_star", w_s, "0 < ω* ≤ 1 (001 Sec. 3)"))
    }
}

/// Solves `q | base + K_p bp + K_i bi` for `(K_p, K_i)`, `q = s² + 2ξ*ω* s + ω*²`; returns the gains
/// and the quotient (module doc). No range check on `ω*` beyond `> 0`.
pub fn place_pair(base: &Poly, bp: &Poly, bi: &Poly, xi_s: f64, w_s: f64) -> Result<(f64, f64, Poly), DesignError> {
    check_xi_star(xi_s)?;
    if !(w_s.is_finite() && w_s > 0.0) {
        return Err(DesignError::out_of_range("omega_star", w_s, "finite and > 0"));
    }
    let q = Poly::new(&[w_s * w_s, 2.0 * xi_s * w_s, 1.0]);
    let (r0, rp, ri) = (base.div_rem(&q).1, bp.div_rem(&q).1, bi.div_rem(&q).1);
    let det = rp.coeff(1) * ri.coeff(0) - ri.coeff(1) * rp.coeff(0);
    let scale = (rp.coeff(1).abs() + rp.coeff(0).abs()) * (ri.coeff(1).abs() + ri.coeff(0).abs());
    if !(det.abs() > 1e-14 * scale) {
        return Err(DesignError::NoSolution(format!(
            "pole-placement equations are singular at ξ* = {}, ω* = {} (det = {})",
            Num(xi_s),
            Num(w_s),
            Num(det)
        )));
    }
    let kp = (-r0.coeff(1) * ri.coeff(0) + ri.coeff(1) * r0.coeff(0)) / det;
    let ki = (-rp.coeff(1) * r0.coeff(0) + r0.coeff(1) * rp.coeff(0)) / det;
    let a = &(base + &bp.scale(kp)) + &bi.scale(ki);
    Ok((kp, ki, a.div_rem(&q).0))
}

/// PI gains by the direct solve (module doc), `ω* ∈ (0, 1]`.
pub fn place_pi(plant: &NormalizedPlant, xi_s: f64, w_s: f64) -> Result<PiPlacement, DesignError> {
    check_omega_star(w_s)?;
    let (n, s) = (plant.n(), Poly::s());
    let base = &Poly::new(&[0.0, 0.0, 1.0]) * &plant.d2();
    let (kp, ki, rest) = place_pair(&base, &(&s * &n), &n, xi_s, w_s)?;
    Ok(PiPlacement { kp, ki, c1: rest.coeff(1) / rest.coeff(2), c0: rest.coeff(0) / rest.coeff(2) })
}

/// PI placement from plain numbers (script entry point): normalized plant `(r, ξ_z)` (eq. 10), assigned pair
/// `(ξ*, ω*)`; the same as [`NormalizedPlant::new`] + [`place_pi`].
pub fn pi_place(r: f64, xi_z: f64, xi_s: f64, w_s: f64) -> Result<PiPlacement, DesignError> {
    place_pi(&NormalizedPlant::new(r, xi_z)?, xi_s, w_s)
}

/// `(num_p, num_i, den_{p,i})` of eq. 16 as polynomials in `ω*`.
pub fn printed_polys(plant: &NormalizedPlant, xi_s: f64) -> (Poly, Poly, Poly) {
    let (r2, z, x) = (plant.r * plant.r, plant.xi_z, xi_s);
    let num_p = Poly::new(&[
        0.0,
        2.0 * x * r2,
        -8.0 * x * x * z * r2,
        8.0 * x * x * x + 8.0 * z * z * x * r2 - 4.0 * x,
        2.0 * z * (1.0 - r2) - 8.0 * z * x * x,
        2.0 * x,
    ]);
    let num_i =
        Poly::new(&[0.0, 0.0, r2, -4.0 * x * z * r2, 4.0 * z * z * r2 - r2 + 4.0 * x * x - 1.0, -4.0 * x * z, 1.0]);
    let den = Poly::new(&[1.0, -4.0 * x * z, -(2.0 - 4.0 * z * z - 4.0 * x * x), -4.0 * x * z, 1.0]);
    (num_p, num_i, den)
}

/// PI gains from the printed closed form (eq. 16), `ω* ∈ (0, 1]`.
pub fn place_pi_printed(plant: &NormalizedPlant, xi_s: f64, w_s: f64) -> Result<(f64, f64), DesignError> {
    check_xi_star(xi_s)?;
    check_omega_star(w_s)?;
    let (np, ni, d) = printed_polys(plant, xi_s);
    let dv = d.eval(w_s);
    if dv.abs() <= 1e-12 * d.coeffs().iter().map(|c| c.abs()).sum::<f64>() {
        return Err(DesignError::NoSolution(format!("den_p,i(ω* = {}) = 0 (ξ* = ξ_z = {})", Num(w_s), Num(xi_s))));
    }
    Ok((np.eval(w_s) / dv, ni.eval(w_s) / dv))
}

/// `∂K_p/∂ω*` and `∂²K_i/∂ω*²` at `ω* = 0` from eq. 16 (exact: `den(0) = 1`, so they are the
/// coefficient of `ω*` in `num_p` and twice that of `ω*²` in `num_i`): `2ξ*r²` and `2r²`.
pub fn derivatives_at_zero(plant: &NormalizedPlant, xi_s: f64) -> (f64, f64) {
    let (np, ni, d) = printed_polys(plant, xi_s);
    (np.coeff(1) / d.coeff(0), 2.0 * ni.coeff(2) / d.coeff(0))
}

/// The admissible range `(0, ω*_max]` (module doc).
pub fn omega_max(plant: &NormalizedPlant, xi_s: f64) -> Result<OmegaMax, DesignError> {
    check_xi_star(xi_s)?;
    let (np, ni, d) = printed_polys(plant, xi_s);
    let first = |p: &Poly| first_root_in(&deflate_origin(p).0, 0.0, 1.0);
    let (rp, ri, rd) = (first(&np)?, first(&ni)?, first(&d)?);
    let mut out = OmegaMax { w_max: 1.0, limit: Limit::Bound, root_num_p: rp, root_num_i: ri, root_den: rd };
    for (root, limit) in [(rp, Limit::NumP), (ri, Limit::NumI), (rd, Limit::Den)] {
        if let Some(x) = root {
            if x < out.w_max || (x == out.w_max && out.limit == Limit::Bound) {
                out.w_max = x;
                out.limit = limit;
            }
        }
    }
    Ok(out)
}

/// Leading principal minors `|H₁|, …, |H_n|` of the Hurwitz matrix `H_ij = a_{n−2j+i}` of `p`
/// (all positive ⇔ all roots in the open left half-plane, for `a_n > 0`).
pub fn hurwitz_minors(p: &Poly) -> Vec<f64> {
    let n = p.degree();
    let a = |k: i64| if (0..=n as i64).contains(&k) { p.coeff(k as usize) } else { 0.0 };
    let h = DMatrix::from_fn(n, n, |i, j| a(n as i64 - 2 * (j as i64 + 1) + (i as i64 + 1)));
    (1..=n).map(|k| h.view((0, 0), (k, k)).into_owned().determinant()).collect()
}

/// `(|H₂|, |H₃|)` as printed in eq. 18 for the PI loop of eqs. 13–14.
pub fn printed_minors(plant: &NormalizedPlant, kp: f64, ki: f64) -> (f64, f64) {
    let (r2, z) = (plant.r * plant.r, plant.xi_z);
    let h2 = 4.0 * z * z * kp * r2
        + 2.0 * z * kp * kp
        + 2.0 * ki * z * (r2 - 1.0)
        + ki * kp
        + 2.0 * r2 * r2 * z
        + kp * (r2 - 1.0);
    let h3 = 8.0 * z * z * z * ki * kp * r2
        + (4.0 * ki * kp * kp + 4.0 * r2 * kp * kp) * z * z
        + 2.0 * kp * (r2 * r2 - 2.0 * ki + kp * kp + ki * ki) * z
        + (4.0 * z * z * ki * ki + kp * kp) * (r2 - 1.0);
    (h2, h3)
}

/// The four roots of `den_{p,i}` by eq. 19: as printed (`printed = true`) or corrected (module doc).
pub fn den_roots(xi_s: f64, xi_z: f64, printed: bool) -> [Complex<f64>; 4] {
    let (x, z) = (Complex::new(xi_s, 0.0), Complex::new(xi_z, 0.0));
    let su = ((x * x - 1.0) * (z * z - 1.0)).sqrt();
    let lead = if printed { x * z * z * 2.0 } else { x * x * z * z * 2.0 };
    let w12 = (lead + x * z * su * 2.0 - z * z - x * x).sqrt();
    let w34 = (lead - x * z * su * 2.0 - z * z - x * x).sqrt();
    [x * z + su + w12, x * z + su - w12, x * z - su + w34, x * z - su - w34]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant(r: f64, xz: f64) -> NormalizedPlant {
        NormalizedPlant::new(r, xz).unwrap()
    }

    #[test]
    fn sec4_example_gains() {
        // 001 Sec. 4: r = 3, ξz = 0.005, ξ* = 1, ω* = 0.65 → Kp = 6.41, Ki = 1.37.
        let p = place_pi(&plant(3.0, 0.005), 1.0, 0.65).unwrap();
        assert_eq!(((p.kp * 100.0).round(), (p.ki * 100.0).round()), (641.0, 137.0), "{p:?}");
        assert!((p.kp - 6.412554911184).abs() < 1e-9 && (p.ki - 1.374170579276).abs() < 1e-9);
        // Second pair in the left half-plane.
        assert!(p.c1 > 0.0 && p.c0 > 0.0);
    }

    #[test]
    fn sec4_gains_by_an_independent_double_root_solve() {
        // ξ* = 1 assigns a double pole at −ω*: a_cl(−ω*) = 0 and a_cl'(−ω*) = 0, with
        // a_cl = s² d₂ + N (K_p s + K_i) (eqs. 13–15): two linear equations in (K_p, K_i), solved by LU.
        let (pl, w) = (plant(3.0, 0.005), 0.65);
        let (n, base) = (pl.n(), &Poly::new(&[0.0, 0.0, 1.0]) * &pl.d2());
        let (sn, dn, db) = (&Poly::s() * &n, n.derivative(), base.derivative());
        let x = -w;
        let m = DMatrix::from_row_slice(2, 2, &[sn.eval(x), n.eval(x), sn.derivative().eval(x), dn.eval(x)]);
        let k = m.lu().solve(&nalgebra::DVector::from_row_slice(&[-base.eval(x), -db.eval(x)])).unwrap();
        let p = pi_place(3.0, 0.005, 1.0, w).unwrap();
        assert!((k[0] - p.kp).abs() < 1e-11 && (k[1] - p.ki).abs() < 1e-11, "{k} vs {p:?}");
        assert_eq!(((k[0] * 100.0).round(), (k[1] * 100.0).round()), (641.0, 137.0)); // Sec. 4: 6.41, 1.37
                                                                                      // The loop is stable (eqs. 17–18: K_p, K_i > 0 suffice) and −ω* is a double root.
        let l = crate::closed_loop::normalized_loops(&pl, &crate::closed_loop::Pid2Dof::pi(p.kp, p.ki, 1.0)).unwrap();
        assert_eq!(l.stability(), Ok(()));
        assert!(l.a_cl.eval(x).abs() < 1e-12 && l.a_cl.derivative().eval(x).abs() < 1e-12);
    }

    #[test]
    fn printed_closed_form_equals_direct_solve() {
        // eq. 16 vs remainder equations, over r, ξz, ξ*, ω*.
        for &(r, xz) in &[(1.2, 0.005), (1.7, 0.02), (3.0, 0.005), (4.0, 0.1)] {
            for &xs in &[0.3, std::f64::consts::FRAC_1_SQRT_2, 1.0, 1.6] {
                for &w in &[0.05, 0.3, 0.65, 0.9, 1.0] {
                    let d = place_pi(&plant(r, xz), xs, w).unwrap();
                    let (kp, ki) = place_pi_printed(&plant(r, xz), xs, w).unwrap();
                    assert!(
                        (d.kp - kp).abs() < 1e-10 && (d.ki - ki).abs() < 1e-10,
                        "{r} {xz} {xs} {w}: {d:?} vs {kp} {ki}"
                    );
                    // The assigned pair really is a factor of a_cl (eq. 15).
                    let a = Poly::from_descending(&[
                        1.0,
                        2.0 * xz * r * r + d.kp,
                        2.0 * xz * d.kp + r * r + d.ki,
                        2.0 * xz * d.ki + d.kp,
                        d.ki,
                    ]);
                    let pr = &Poly::new(&[w * w, 2.0 * xs * w, 1.0]) * &Poly::new(&[d.c0, d.c1, 1.0]);
                    assert!((0..5).all(|i| (a.coeff(i) - pr.coeff(i)).abs() < 1e-10));
                }
            }
        }
    }

    #[test]
    fn eq20_properties_and_the_misprinted_second_derivative() {
        // Direct solve near ω* = 0: Kp/ω* → 2ξ*r², Ki/ω*² → r² (so ∂²Ki/∂ω*² = 2r², not 2r as printed).
        let (r, xs) = (3.0, 1.0);
        let pl = plant(r, 0.005);
        let h = 1e-5;
        let p = place_pi(&pl, xs, h).unwrap();
        assert!((p.kp / h - 2.0 * xs * r * r).abs() < 1e-3 * 2.0 * xs * r * r, "{}", p.kp / h);
        assert!((p.ki / (h * h) - r * r).abs() < 1e-3 * r * r, "{}", p.ki / (h * h));
        // ∂Ki/∂ω* = 0 at 0: Ki = O(ω*²).
        assert!(p.ki / h < 1e-3);
        let (dkp, d2ki) = derivatives_at_zero(&pl, xs);
        assert_eq!((dkp, d2ki), (2.0 * xs * r * r, 2.0 * r * r));
        assert!((d2ki - 2.0 * r).abs() > 1.0); // the printed 2r = 6 is not 18
                                               // Kp(0) = Ki(0) = 0 from eq. 16.
        let (np, ni, _) = printed_polys(&pl, xs);
        assert_eq!((np.eval(0.0), ni.eval(0.0)), (0.0, 0.0));
    }

    #[test]
    fn admissible_range_by_sturm() {
        // 001 Sec. 4 (r = 3, ξ* = 1): Kp, Ki > 0 on all of (0, 1] → ω*_max = 1.
        let m = omega_max(&plant(3.0, 0.005), 1.0).unwrap();
        assert_eq!((m.w_max, m.limit), (1.0, Limit::Bound), "{m:?}");
        // Low ξ* (comparable to the plant damping ξ = r ξz): numerator roots in (0, 1]. Check against a
        // sign scan of the gains; `num_i(1)/1 = 4(ξ* − ξz)(ξ* − ξz r²)` < 0 for ξz < ξ* < ξz r².
        for &(r, xz, xs, lim) in &[
            (1.2, 0.3, 0.1, Limit::NumP),
            (1.5, 0.1, 0.05, Limit::NumP),
            (2.0, 0.05, 0.1, Limit::NumI),
            (3.0, 0.01, 0.05, Limit::NumI),
            (1.7, 0.02, 0.7, Limit::Bound),
        ] {
            let pl = plant(r, xz);
            let m = omega_max(&pl, xs).unwrap();
            assert_eq!(m.limit, lim, "{m:?}");
            let scan = (1..=100_000)
                .map(|i| i as f64 * 1e-5)
                .find(|&w| {
                    let (kp, ki) = place_pi_printed(&pl, xs, w).unwrap();
                    kp <= 0.0 || ki <= 0.0
                })
                .unwrap_or(1.0);
            assert!((m.w_max - scan).abs() < 1.1e-5, "r = {r}, ξ* = {xs}: {m:?} vs scan {scan}");
            if m.limit != Limit::Bound {
                let (kp, ki) = place_pi_printed(&pl, xs, m.w_max).unwrap();
                assert!(kp.abs().min(ki.abs()) < 1e-9, "{kp} {ki}");
            }
        }
        // ξ* = ξz: den vanishes at ω* = 1 (eq. 19, special case).
        let m = omega_max(&plant(2.0, 0.3), 0.3).unwrap();
        assert!(m.root_den.is_some_and(|w| (w - 1.0).abs() < 1e-6), "{m:?}");
        assert!(place_pi_printed(&plant(2.0, 0.3), 0.3, 1.0).is_err());
        // There the assigned pair is the plant's antiresonance N(s): the equations are singular.
        assert!(matches!(place_pi(&plant(2.0, 0.3), 0.3, 1.0), Err(DesignError::NoSolution(_))));
    }

    #[test]
    fn hurwitz_minors_printed_and_against_roots() {
        let pl = plant(3.0, 0.005);
        for &(kp, ki) in &[(6.41, 1.37), (0.1, 9.0), (20.0, 0.01), (1.0, 1.0)] {
            let a = Poly::from_descending(&[1.0, 0.09 + kp, 0.01 * kp + 9.0 + ki, 0.01 * ki + kp, ki]);
            let m = hurwitz_minors(&a);
            let (h2, h3) = printed_minors(&pl, kp, ki);
            assert!((m[1] - h2).abs() < 1e-10 * h2.abs() && (m[2] - h3).abs() < 1e-10 * h3.abs(), "{m:?} vs {h2} {h3}");
            assert!((m[3] - ki * m[2]).abs() < 1e-10 * m[3].abs()); // |H4| = a0 |H3|
            assert!(m.iter().all(|&x| x > 0.0) && a.roots().unwrap().iter().all(|z| z.re < 0.0));
        }
        // Negative gains: the minors' verdict agrees with the roots.
        for &(kp, ki) in &[(-0.5, 1.0), (1.0, -0.2), (-0.05, 0.5), (0.001, 30.0)] {
            let a = Poly::from_descending(&[1.0, 0.09 + kp, 0.01 * kp + 9.0 + ki, 0.01 * ki + kp, ki]);
            let stable_h = hurwitz_minors(&a).iter().all(|&x| x > 0.0);
            let stable_r = a.roots().unwrap().iter().all(|z| z.re < 0.0);
            assert_eq!(stable_h, stable_r, "Kp = {kp}, Ki = {ki}");
        }
    }

    #[test]
    fn eq19_denominator_roots() {
        for &(xs, xz) in &[(1.0, 0.005), (0.7, 0.005), (1.5, 0.05), (0.3, 0.1)] {
            let (_, _, d) = printed_polys(&plant(2.0, xz), xs);
            let scale = 1.0 + 4.0 * xs * xs;
            let worst = |rs: [Complex<f64>; 4]| rs.iter().map(|&w| d.eval_c(w).norm()).fold(0.0, f64::max);
            assert!(worst(den_roots(xs, xz, false)) < 1e-12 * scale, "corrected ξ* = {xs}");
            let printed = worst(den_roots(xs, xz, true));
            if xs == 1.0 {
                assert!(printed < 1e-12); // printed form exact only at ξ* = 1
            } else {
                assert!(printed > 1e-6, "ξ* = {xs}: printed eq. 19 residual {printed}");
            }
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let pl = plant(3.0, 0.005);
        for w in [0.0, -0.1, 1.0001, f64::NAN] {
            assert!(matches!(place_pi(&pl, 1.0, w), Err(DesignError::OutOfRange { name: "omega_star", .. })), "{w}");
            assert!(place_pi_printed(&pl, 1.0, w).is_err());
        }
        for xs in [0.0, -1.0, f64::INFINITY] {
            assert!(matches!(place_pi(&pl, xs, 0.5), Err(DesignError::OutOfRange { name: "xi_star", .. })));
            assert!(omega_max(&pl, xs).is_err());
        }
    }
}
