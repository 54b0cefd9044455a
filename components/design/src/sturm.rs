//! Sturm sequences: counting and isolating the real roots of a polynomial (used by 001 Sec. 3
//! for the admissible range `ω* ∈ (0, ω*_max]`, and by [`crate::freq`] for exact peaks and bandwidths).
//!
//! Chain: `p₀ = p`, `p₁ = p'`, `p_{k+1} = −rem(p_{k−1}, p_k)` until the remainder vanishes; each
//! member is rescaled to max-abs coefficient 1 (a positive factor, which keeps all signs). A
//! remainder counts as zero when every coefficient is below `100 ε (1 + ‖q‖∞)` (ε = machine
//! epsilon, `q` the quotient of that step): the rounding level of the subtraction, so roots
//! closer than about `√(100 ε)` relative may merge into one multiple root.
//!
//! Sturm's theorem: with `V(x)` the number of sign changes (zeros skipped) of `p₀(x), p₁(x), …`,
//! the number of **distinct** real roots in `(a, b]` is `V(a) − V(b)` (for `p(a) ≠ 0`; multiple
//! roots count once).
//!
//! Isolation: bisection of `(a, b]` until each piece holds one root; polishing: bisection on the
//! sign of `p` to the last representable bit when `p` changes sign there (odd multiplicity), else
//! Sturm bisection down to a width of `4 ε max(1, |x|)`.

use crate::error::DesignError;
use crate::poly::Poly;

/// The Sturm chain of a polynomial.
#[derive(Debug, Clone, PartialEq)]
pub struct SturmChain {
    seq: Vec<Poly>,
}

fn max_abs(p: &Poly) -> f64 {
    p.coeffs().iter().fold(0.0, |m, &c| m.max(c.abs()))
}

fn unit(p: &Poly) -> Poly {
    let m = max_abs(p);
    if m > 0.0 {
        p.scale(1.0 / m)
    } else {
        p.clone()
    }
}

/// Removes the roots at `0`: returns `(q, m)` with `p = sᵐ q`, `q(0) ≠ 0` (exact zero low coefficients).
pub fn deflate_origin(p: &Poly) -> (Poly, usize) {
    let c = p.coeffs();
    let m = c.iter().take_while(|&&x| x == 0.0).count().min(c.len() - 1);
    (Poly::new(&c[m..]), m)
}

/// Cauchy bound: every root `z` of `p` has `|z| < 1 + max_i |a_i / a_n|`.
pub fn root_bound(p: &Poly) -> f64 {
    let n = p.degree();
    let lead = p.leading().abs();
    1.0 + p.coeffs()[..n].iter().fold(0.0, |m: f64, &a| m.max(a.abs() / lead))
}

impl SturmChain {
    /// The chain of `p`; `p` must be nonzero with finite coefficients.
    pub fn new(p: &Poly) -> Result<Self, DesignError> {
        if p.is_zero() || p.coeffs().iter().any(|c| !c.is_finite()) {
            return Err(DesignError::Invalid {
                what: "polynomial for a Sturm chain",
                why: format!("{p} (allowed: nonzero, finite coefficients)"),
            });
        }
        let mut seq = vec![unit(p)];
        if p.degree() == 0 {
            return Ok(SturmChain { seq });
        }
        seq.push(unit(&p.derivative()));
        loop {
            let (a, b) = (&seq[seq.len() - 2], &seq[seq.len() - 1]);
            if b.degree() == 0 {
                break;
            }
            let (q, r) = a.div_rem(b);
            let tol = 100.0 * f64::EPSILON * (1.0 + max_abs(&q));
            if max_abs(&r) <= tol {
                break;
            }
            seq.push(unit(&r.scale(-1.0)));
        }
        Ok(SturmChain { seq })
    }
    /// The chain members `p₀, p₁, …` (each scaled to max-abs coefficient 1).
    pub fn members(&self) -> &[Poly] {
        &self.seq
    }
    /// `V(x)`: sign changes of `p₀(x), p₁(x), …`, zeros skipped.
    pub fn sign_changes(&self, x: f64) -> usize {
        let mut last = 0.0;
        let mut n = 0;
        for p in &self.seq {
            let v = p.eval(x);
            if v != 0.0 {
                if last != 0.0 && (v > 0.0) != (last > 0.0) {
                    n += 1;
                }
                last = v;
            }
        }
        n
    }
    /// Number of distinct real roots in `(a, b]` (`0` when `b ≤ a`).
    pub fn count(&self, a: f64, b: f64) -> usize {
        if b <= a {
            return 0;
        }
        self.sign_changes(a).saturating_sub(self.sign_changes(b))
    }
    /// The distinct real roots in `(a, b]`, ascending (isolation by bisection, then polishing).
    pub fn roots_in(&self, a: f64, b: f64) -> Vec<f64> {
        let mut out = Vec::new();
        self.isolate(a, b, self.count(a, b), 0, &mut out);
        out
    }
    fn isolate(&self, a: f64, b: f64, n: usize, depth: usize, out: &mut Vec<f64>) {
        if n == 0 {
            return;
        }
        let m = 0.5 * (a + b);
        if n == 1 || depth > 200 || m <= a || m >= b {
            out.push(self.polish(a, b));
            return;
        }
        let left = self.count(a, m);
        self.isolate(a, m, left, depth + 1, out);
        self.isolate(m, b, n.saturating_sub(left), depth + 1, out);
    }
    /// The single root in `(a, b]`, to full precision.
    fn polish(&self, mut a: f64, mut b: f64) -> f64 {
        let p = &self.seq[0];
        if p.eval(b) == 0.0 {
            return b;
        }
        let (fa, fb) = (p.eval(a), p.eval(b));
        if fa * fb < 0.0 {
            // Sign bisection: the root of odd multiplicity.
            for _ in 0..2100 {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                let fm = p.eval(m);
                if fm == 0.0 {
                    return m;
                }
                if (fm > 0.0) == (fa > 0.0) {
                    a = m;
                } else {
                    b = m;
                }
            }
            return 0.5 * (a + b);
        }
        // Even multiplicity: keep the half that Sturm counts the root in.
        for _ in 0..2100 {
            let m = 0.5 * (a + b);
            if m <= a || m >= b || b - a <= 4.0 * f64::EPSILON * m.abs().max(1.0) {
                break;
            }
            if self.count(a, m) >= 1 {
                b = m;
            } else {
                a = m;
            }
        }
        0.5 * (a + b)
    }
}

/// Distinct real roots of `p` in `(a, b]`, ascending.
pub fn real_roots_in(p: &Poly, a: f64, b: f64) -> Result<Vec<f64>, DesignError> {
    Ok(SturmChain::new(p)?.roots_in(a, b))
}

/// Distinct positive real roots of `p` (in `(0, root_bound]`), ascending; roots at `0` are
/// deflated first (exact zero low coefficients).
pub fn positive_roots(p: &Poly) -> Result<Vec<f64>, DesignError> {
    let (q, _) = deflate_origin(p);
    if q.degree() == 0 {
        SturmChain::new(&q)?;
        return Ok(Vec::new());
    }
    real_roots_in(&q, 0.0, root_bound(&q))
}

/// The smallest real root of `p` in `(a, b]`, if any.
pub fn first_root_in(p: &Poly, a: f64, b: f64) -> Result<Option<f64>, DesignError> {
    let ch = SturmChain::new(p)?;
    let n = ch.count(a, b);
    if n == 0 {
        return Ok(None);
    }
    // Shrink to the leftmost root by bisection on the count of (a, m].
    let (mut lo, mut hi) = (a, b);
    for _ in 0..200 {
        if ch.count(lo, hi) <= 1 {
            break;
        }
        let m = 0.5 * (lo + hi);
        if ch.count(lo, m) >= 1 {
            hi = m;
        } else {
            lo = m;
        }
    }
    Ok(ch.roots_in(lo, hi).first().copied())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_roots(roots: &[f64]) -> Poly {
        roots.iter().fold(Poly::constant(1.0), |p, &r| &p * &Poly::new(&[-r, 1.0]))
    }

    #[test]
    fn counts_known_roots_on_intervals() {
        // (x+2)(x−0.5)(x−1)(x−3)
        let ch = SturmChain::new(&from_roots(&[-2.0, 0.5, 1.0, 3.0])).unwrap();
        assert_eq!(ch.count(-10.0, 10.0), 4);
        assert_eq!(ch.count(0.0, 1.0), 2); // (0, 1] includes the root at 1
        assert_eq!(ch.count(0.5, 1.0), 1); // (0.5, 1] excludes 0.5
        assert_eq!(ch.count(1.0, 2.9), 0);
        assert_eq!(ch.count(-3.0, 0.0), 1);
    }

    #[test]
    fn isolates_close_roots() {
        let want = [0.3, 0.5, 0.5 + 1e-4, 0.5 + 2e-4, 0.9];
        let r = real_roots_in(&from_roots(&want), 0.0, 1.0).unwrap();
        assert_eq!(r.len(), 5, "{r:?}");
        // The cluster at 0.5 is ill-conditioned: p(x) ≈ 2.4e-9 (x − 0.5) there while rounding of
        // p(x) is ≈ 1e-16, so the attainable accuracy is ≈ 1e-7; the isolated roots are exact.
        for (a, b) in r.iter().zip(want) {
            let tol = if (b - 0.5f64).abs() < 1e-3 { 2e-7 } else { 1e-12 };
            assert!((a - b).abs() < tol, "{a} vs {b}");
        }
        // Closer pair (1e-6) with a complex pair around: x² + 1 has no real roots.
        let p = &from_roots(&[0.25, 0.25 + 1e-6]) * &Poly::new(&[1.0, 0.0, 1.0]);
        let r = real_roots_in(&p, 0.0, 1.0).unwrap();
        assert_eq!(r.len(), 2, "{r:?}");
        assert!((r[0] - 0.25).abs() < 1e-9 && (r[1] - 0.25 - 1e-6).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn multiple_roots_count_once_and_are_found() {
        // (x − 0.7)² (x − 0.2)³ (x + 1)
        let p = from_roots(&[0.7, 0.7, 0.2, 0.2, 0.2, -1.0]);
        let ch = SturmChain::new(&p).unwrap();
        assert_eq!(ch.count(0.0, 1.0), 2);
        let r = ch.roots_in(0.0, 1.0);
        assert!((r[0] - 0.2).abs() < 1e-6 && (r[1] - 0.7).abs() < 1e-7, "{r:?}");
    }

    #[test]
    fn first_root_and_positive_roots() {
        let p = &from_roots(&[0.0, 0.0, 0.4, 0.8, -0.3]) * &Poly::new(&[2.0, 1.0, 1.0]);
        assert_eq!(deflate_origin(&p).1, 2);
        let r = positive_roots(&p).unwrap();
        assert!(r.len() == 2 && (r[0] - 0.4).abs() < 1e-13 && (r[1] - 0.8).abs() < 1e-13, "{r:?}");
        assert!((first_root_in(&p, 0.1, 1.0).unwrap().unwrap() - 0.4).abs() < 1e-13);
        assert_eq!(first_root_in(&p, 0.81, 5.0).unwrap(), None);
        assert_eq!(positive_roots(&Poly::new(&[0.0, 0.0, 3.0])).unwrap(), Vec::<f64>::new());
        // Root bound holds.
        let q = from_roots(&[-7.0, 2.0, 5.5]);
        assert!(root_bound(&q) > 7.0);
    }

    #[test]
    fn rejects_zero_and_non_finite() {
        assert!(SturmChain::new(&Poly::constant(0.0)).is_err());
        assert!(SturmChain::new(&Poly::new(&[1.0, f64::NAN])).is_err());
    }
}
