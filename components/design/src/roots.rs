//! Complex roots of a real polynomial: Aberth–Ehrlich simultaneous iteration, **bounded**.
//!
//! nalgebra's `complex_eigenvalues`/Schur of a companion matrix was seen to loop forever on structured
//! matrices of this project (e.g. the m-IPD τ-polynomial `τ⁴ − 140 τ² + 1750` at `q = 0.7`), so it is not
//! used. Instead, for `p(s) = Σ a_k s^k` of degree `n` (exact zero roots split off first, degrees 1–2 in
//! closed form):
//!
//! ```text
//! z_i ← z_i − w_i,   w_i = (p/p')(z_i) / (1 − (p/p')(z_i) Σ_{j≠i} 1/(z_i − z_j))      (Gauss–Seidel sweep)
//! ```
//!
//! - Start: Bini's initialization — the upper convex hull of `(k, ln|a_k|)` gives, per hull edge
//!   `(k, l)`, `l − k` points on the circle of radius `(|a_k|/|a_l|)^{1/(l−k)}` (angles spread, offset 0.7).
//! - Stop (per root): `|p(z_i)| ≤ 4 n ε Σ |a_k| |z_i|^k` (the rounding level of Horner's rule: the value is
//!   indistinguishable from 0) or `|w_i| ≤ ε |z_i|`. Converged roots stay in the sums.
//! - Cap: [`MAX_SWEEPS`] sweeps; if some root has not met the stopping rule the result is
//!   [`DesignError::NotConverged`] (never an endless loop, never a silent NaN).
//! - A root with `|Im z| ≤ 1e-12 |z|` whose real part alone satisfies the rounding-level test is returned as
//!   real (imaginary part exactly 0).
//!
//! Accuracy is that of the problem's conditioning: simple roots to a few ulps relative, an `m`-fold root
//! to about `ε^{1/m}`.

use crate::error::DesignError;
use crate::poly::Poly;
use nalgebra::Complex;

/// Largest number of Aberth sweeps.
pub const MAX_SWEEPS: usize = 500;

type C = Complex<f64>;

/// All roots of `p` with multiplicity, sorted by `(re, im)` (module doc).
pub fn roots(p: &Poly) -> Result<Vec<C>, DesignError> {
    let c = p.coeffs();
    if p.is_zero() || c.iter().any(|x| !x.is_finite()) {
        return Err(DesignError::Invalid {
            what: "polynomial for root finding",
            why: format!("{p} (allowed: nonzero, finite coefficients)"),
        });
    }
    let m = c.iter().take_while(|&&x| x == 0.0).count();
    let a = &c[m..];
    let mut out = vec![C::new(0.0, 0.0); m];
    match a.len() - 1 {
        0 => {}
        1 => out.push(C::new(-a[0] / a[1], 0.0)),
        2 => out.extend(quadratic(a[2], a[1], a[0])),
        _ => out.extend(aberth(p, a)?),
    }
    out.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    Ok(out)
}

/// Roots of `a2 s² + a1 s + a0` (`a2, a0 ≠ 0`), cancellation-free.
fn quadratic(a2: f64, a1: f64, a0: f64) -> [C; 2] {
    let disc = a1 * a1 - 4.0 * a2 * a0;
    if disc >= 0.0 {
        let sgn = if a1 >= 0.0 { 1.0 } else { -1.0 };
        let q = -0.5 * (a1 + sgn * disc.sqrt());
        [C::new(q / a2, 0.0), C::new(a0 / q, 0.0)]
    } else {
        let (re, im) = (-a1 / (2.0 * a2), (-disc).sqrt() / (2.0 * a2.abs()));
        [C::new(re, -im), C::new(re, im)]
    }
}

/// `(p(z), p'(z), Σ |a_k| |z|^k)` by Horner.
fn horner(a: &[f64], z: C) -> (C, C, f64) {
    let (mut v, mut d, mut b) = (C::new(0.0, 0.0), C::new(0.0, 0.0), 0.0);
    let r = z.norm();
    for &ak in a.iter().rev() {
        d = d * z + v;
        v = v * z + ak;
        b = b * r + ak.abs();
    }
    (v, d, b)
}

/// Bini's starting points (module doc).
fn start(a: &[f64]) -> Vec<C> {
    let n = a.len() - 1;
    let pts: Vec<(usize, f64)> =
        a.iter().enumerate().filter(|(_, &x)| x != 0.0).map(|(k, &x)| (k, x.abs().ln())).collect();
    let mut hull: Vec<(usize, f64)> = Vec::new();
    for &pt in &pts {
        while hull.len() >= 2 {
            let (o, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            let cross = (b.0 as f64 - o.0 as f64) * (pt.1 - o.1) - (b.1 - o.1) * (pt.0 as f64 - o.0 as f64);
            if cross >= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(pt);
    }
    let mut z = Vec::with_capacity(n);
    for (e, w) in hull.windows(2).enumerate() {
        let (k, l) = (w[0].0, w[1].0);
        let d = (l - k) as f64;
        let u = ((w[0].1 - w[1].1) / d).exp();
        for j in 0..l - k {
            let th = 2.0 * std::f64::consts::PI * (j as f64 / d + e as f64 / n as f64) + 0.7;
            z.push(C::from_polar(u, th));
        }
    }
    z
}

fn aberth(p: &Poly, a: &[f64]) -> Result<Vec<C>, DesignError> {
    let n = a.len() - 1;
    let eps = f64::EPSILON;
    let tol = 4.0 * n as f64 * eps;
    let mut z = start(a);
    let mut done = vec![false; n];
    for _ in 0..MAX_SWEEPS {
        for i in 0..n {
            if done[i] {
                continue;
            }
            let (v, d, b) = horner(a, z[i]);
            if v.norm() <= tol * b {
                done[i] = true;
                continue;
            }
            let ratio = v / d;
            let sum: C = (0..n).filter(|&j| j != i).map(|j| 1.0 / (z[i] - z[j])).sum();
            let w = ratio / (1.0 - ratio * sum);
            if w.re.is_finite() && w.im.is_finite() {
                z[i] -= w;
                if w.norm() <= eps * z[i].norm() {
                    done[i] = true;
                }
            } else {
                // p'(z) = 0 or coincident iterates: nudge off the singular point.
                z[i] = z[i] * C::new(1.0 + 1e-3, 1e-3) + C::new(1e-10, 1e-10);
            }
        }
        if done.iter().all(|&x| x) {
            for zi in z.iter_mut() {
                let (v, _, b) = horner(a, C::new(zi.re, 0.0));
                if zi.im != 0.0 && zi.im.abs() <= 1e-12 * zi.norm() && v.norm() <= tol * b {
                    zi.im = 0.0;
                }
            }
            return Ok(z);
        }
    }
    Err(DesignError::NotConverged {
        method: "Aberth–Ehrlich polynomial root finding",
        iterations: MAX_SWEEPS,
        detail: format!("{} of {n} roots of {p} unconverged", done.iter().filter(|&&x| !x).count()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_roots(rs: &[C]) -> Poly {
        // Real polynomial from roots given as reals or conjugate pairs (only the upper one listed).
        let mut p = Poly::constant(1.0);
        for r in rs {
            let f = if r.im == 0.0 { Poly::new(&[-r.re, 1.0]) } else { Poly::new(&[r.norm_sqr(), -2.0 * r.re, 1.0]) };
            p = &p * &f;
        }
        p
    }

    fn expand(rs: &[C]) -> Vec<C> {
        rs.iter().flat_map(|r| if r.im == 0.0 { vec![*r] } else { vec![*r, r.conj()] }).collect()
    }

    fn check(rs: &[C], tol: f64) {
        let got = roots(&from_roots(rs)).unwrap();
        let want = expand(rs);
        assert_eq!(got.len(), want.len());
        for w in &want {
            let d = got.iter().map(|g| (g - w).norm()).fold(f64::INFINITY, f64::min);
            assert!(d <= tol * w.norm().max(1.0), "root {w} missing: {got:?}");
        }
    }

    #[test]
    fn known_roots_including_light_damping_and_spread_moduli() {
        check(&[C::new(-1.0, 0.0), C::new(-2.0, 0.0), C::new(-1.0, 2.0)], 1e-13);
        // ξ = 0.005 resonance at 3, antiresonance at 1, a slow and a fast real pole.
        check(
            &[
                C::new(-0.015, 3.0 * (1.0f64 - 2.5e-5).sqrt()),
                C::new(-0.005, 1.0),
                C::new(-1e-3, 0.0),
                C::new(-800.0, 0.0),
            ],
            1e-11,
        );
        // Degree 10, mixed.
        check(
            &[
                C::new(0.3, 0.0),
                C::new(-0.7, 1.1),
                C::new(2.0, -0.5),
                C::new(-5.0, 0.0),
                C::new(0.01, 0.2),
                C::new(7.0, 0.0),
                C::new(-0.2, 0.0),
            ],
            1e-10,
        );
    }

    #[test]
    fn the_mipd_tau_quartic_that_hung_the_eigen_solver() {
        // u² − 200 q u + 2500 q in u = τ² at q = 0.7 (cra module docs): τ = ±√(70 ± 50√1.26).
        let p = Poly::new(&[1750.0, 0.0, -140.0, 0.0, 1.0]);
        let r = roots(&p).unwrap();
        let mut want: Vec<f64> = [70.0 - 50.0 * 1.26f64.sqrt(), 70.0 + 50.0 * 1.26f64.sqrt()]
            .iter()
            .flat_map(|u: &f64| [-u.sqrt(), u.sqrt()])
            .collect();
        want.sort_by(f64::total_cmp);
        for (g, w) in r.iter().zip(&want) {
            assert!(g.im == 0.0 && (g.re - w).abs() < 1e-12 * w.abs(), "{r:?} vs {want:?}");
        }
    }

    #[test]
    fn multiple_and_zero_roots() {
        // (s+1)³ (s − 0.5)² s²: triple root to ≈ ε^{1/3}, double to ≈ ε^{1/2}.
        let p = &from_roots(&[C::new(-1.0, 0.0); 3]) * &from_roots(&[C::new(0.5, 0.0); 2]);
        let p = &p * &Poly::new(&[0.0, 0.0, 1.0]);
        let r = roots(&p).unwrap();
        assert_eq!(r.len(), 7);
        assert_eq!(r.iter().filter(|z| z.norm() == 0.0).count(), 2);
        assert_eq!(r.iter().filter(|z| (*z - C::new(-1.0, 0.0)).norm() < 1e-4).count(), 3, "{r:?}");
        assert_eq!(r.iter().filter(|z| (*z - C::new(0.5, 0.0)).norm() < 1e-6).count(), 2, "{r:?}");
        // Closed forms of degree 1, 2.
        assert_eq!(roots(&Poly::new(&[3.0, 2.0])).unwrap(), vec![C::new(-1.5, 0.0)]);
        assert_eq!(roots(&Poly::new(&[5.0, 2.0, 1.0])).unwrap(), vec![C::new(-1.0, -2.0), C::new(-1.0, 2.0)]);
        assert_eq!(roots(&Poly::new(&[-4.0, 0.0, 1.0])).unwrap(), vec![C::new(-2.0, 0.0), C::new(2.0, 0.0)]);
        assert_eq!(roots(&Poly::constant(2.0)).unwrap(), vec![]);
    }

    #[test]
    fn many_closed_loop_polynomials_terminate() {
        // m-IPD characteristic polynomials over a (q, gains) grid (eq. 14), each with a residual check.
        for i in 1..40 {
            let q = i as f64 / 40.0;
            for &(kp, ki, kd, td) in &[(0.3, 0.05, -0.6, 0.02), (1.0, 0.2, 0.5, 0.3), (-0.4, 2.0, 0.0, 1e-4)] {
                let c = Poly::from_descending(&[q * td, q + kd, td + kp, 1.0 + ki + kd, kp, ki]);
                let r = roots(&c).unwrap();
                assert_eq!(r.len(), 5);
                for z in r {
                    let (v, _, b) = horner(c.coeffs(), z);
                    assert!(v.norm() <= 1e-9 * b, "q = {q}: |p({z})| = {}", v.norm());
                }
            }
        }
    }

    #[test]
    fn random_polynomials_converge_with_small_residuals() {
        // 3000 pseudo-random real polynomials (degree 3–12; roots real or in conjugate pairs with moduli over
        // four decades, damping down to 1e-3): every call terminates, finds all roots, and each root found
        // is within 1e-6 relative of a true one (these are well separated by construction).
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut tested = 0;
        for _ in 0..3000 {
            let k = 2 + (rnd() * 6.0) as usize;
            let mut rs = Vec::new();
            for _ in 0..k {
                let m = 10f64.powf(4.0 * rnd() - 2.0);
                if rnd() < 0.4 {
                    rs.push(C::new(if rnd() < 0.7 { -m } else { m }, 0.0));
                } else {
                    let xi = 10f64.powf(-3.0 * rnd());
                    rs.push(C::new(-xi * m, m * (1.0 - xi * xi).sqrt()));
                }
            }
            // Separate coincident draws so that every root is simple and well conditioned.
            let ok = rs
                .iter()
                .enumerate()
                .all(|(i, a)| rs[..i].iter().all(|b| (a - b).norm() > 0.2 * a.norm().max(b.norm())));
            if !ok {
                continue;
            }
            tested += 1;
            let got = roots(&from_roots(&rs)).unwrap();
            let want = expand(&rs);
            assert_eq!(got.len(), want.len());
            for w in &want {
                let d = got.iter().map(|g| (g - w).norm()).fold(f64::INFINITY, f64::min);
                assert!(d <= 1e-6 * w.norm(), "root {w} of {rs:?}: {got:?}");
            }
        }
        assert!(tested > 1000, "only {tested} polynomials tested");
    }

    #[test]
    fn bad_polynomials_are_errors() {
        assert!(matches!(roots(&Poly::constant(0.0)), Err(DesignError::Invalid { .. })));
        assert!(matches!(roots(&Poly::new(&[1.0, f64::NAN, 1.0])), Err(DesignError::Invalid { .. })));
    }
}
