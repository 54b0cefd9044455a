//! Real polynomials: arithmetic, evaluation, roots, Routh–Hurwitz.
//!
//! Coefficients are stored in **ascending** powers: `c[i]` multiplies `sⁱ`,
//! matching the papers' `a_0 + a_1 s + … + a_n sⁿ` (000 eq. 15).

use crate::error::DesignError;
pub use crate::types::RouthViolation;
use nalgebra::Complex;
use serde::{Deserialize, Serialize};
use std::fmt;
use torsion_core::Num;

/// A real polynomial `Σ c[i] sⁱ` with trailing (highest-power) zeros trimmed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Poly {
    c: Vec<f64>,
}

impl Poly {
    /// From ascending coefficients `a_0, a_1, …` (trailing zeros are removed).
    pub fn new(ascending: &[f64]) -> Self {
        let mut c = ascending.to_vec();
        while c.len() > 1 && c.last() == Some(&0.0) {
            c.pop();
        }
        if c.is_empty() {
            c.push(0.0);
        }
        Poly { c }
    }
    /// From descending coefficients `a_n, …, a_0` (the order printed in the papers).
    pub fn from_descending(descending: &[f64]) -> Self {
        let mut c = descending.to_vec();
        c.reverse();
        Poly::new(&c)
    }
    /// The constant polynomial `x`.
    pub fn constant(x: f64) -> Self {
        Poly::new(&[x])
    }
    /// The monomial `s`.
    pub fn s() -> Self {
        Poly::new(&[0.0, 1.0])
    }
    /// Ascending coefficients.
    pub fn coeffs(&self) -> &[f64] {
        &self.c
    }
    /// Coefficient of `sⁱ` (0 beyond the degree).
    pub fn coeff(&self, i: usize) -> f64 {
        self.c.get(i).copied().unwrap_or(0.0)
    }
    /// Degree (0 for a constant, also for the zero polynomial).
    pub fn degree(&self) -> usize {
        self.c.len() - 1
    }
    /// Whether every coefficient is 0.
    pub fn is_zero(&self) -> bool {
        self.c.iter().all(|&x| x == 0.0)
    }
    /// Coefficient of the highest power.
    pub fn leading(&self) -> f64 {
        *self.c.last().unwrap_or(&0.0)
    }
    /// Value at real `x` (Horner).
    pub fn eval(&self, x: f64) -> f64 {
        self.c.iter().rev().fold(0.0, |acc, &a| acc * x + a)
    }
    /// Value at complex `z` (Horner).
    pub fn eval_c(&self, z: Complex<f64>) -> Complex<f64> {
        self.c.iter().rev().fold(Complex::new(0.0, 0.0), |acc, &a| acc * z + a)
    }
    /// `dp/ds`.
    pub fn derivative(&self) -> Poly {
        if self.c.len() <= 1 {
            return Poly::constant(0.0);
        }
        Poly::new(&self.c.iter().enumerate().skip(1).map(|(i, &a)| a * i as f64).collect::<Vec<_>>())
    }
    /// `k · p`.
    pub fn scale(&self, k: f64) -> Poly {
        Poly::new(&self.c.iter().map(|&a| a * k).collect::<Vec<_>>())
    }
    /// `p(k s)`: time scaling (e.g. normalization `s = ω_a s*`).
    pub fn compose_scale(&self, k: f64) -> Poly {
        let mut f = 1.0;
        let c: Vec<f64> = self
            .c
            .iter()
            .map(|&a| {
                let r = a * f;
                f *= k;
                r
            })
            .collect();
        Poly::new(&c)
    }
    /// Euclidean division: `(quotient, remainder)` with `self = q·d + r`, `deg r < deg d`.
    pub fn div_rem(&self, d: &Poly) -> (Poly, Poly) {
        assert!(!d.is_zero(), "division by the zero polynomial");
        let mut r = self.c.clone();
        let dn = d.degree();
        if self.degree() < dn {
            return (Poly::constant(0.0), self.clone());
        }
        let mut q = vec![0.0; self.degree() - dn + 1];
        for i in (0..q.len()).rev() {
            let k = r[i + dn] / d.leading();
            q[i] = k;
            for (j, &dj) in d.c.iter().enumerate() {
                r[i + j] -= k * dj;
            }
            r[i + dn] = 0.0;
        }
        r.truncate(dn.max(1));
        (Poly::new(&q), Poly::new(&r))
    }

    /// All complex roots (with multiplicity), sorted by real then imaginary part: [`crate::roots::roots`]
    /// (Aberth–Ehrlich simultaneous iteration, bounded, with a rounding-level stopping rule).
    /// Errors on a zero polynomial, non-finite coefficients, or non-convergence within the cap.
    pub fn roots(&self) -> Result<Vec<Complex<f64>>, DesignError> {
        crate::roots::roots(self)
    }

    /// Routh–Hurwitz test: `Ok(())` when all roots lie in the open left half-plane,
    /// otherwise the first violated condition.
    pub fn routh(&self) -> Result<(), RouthViolation> {
        routh(self)
    }
}

impl fmt::Display for Poly {
    /// Descending form, e.g. `0.5 s^4 + 1.2 s^3 + 1`, coefficients through [`Num`] (about 6 significant
    /// digits: for messages, not for data).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        for (i, &a) in self.c.iter().enumerate().rev() {
            if a == 0.0 && !(first && i == 0) {
                continue;
            }
            if !first {
                write!(f, " {} ", if a < 0.0 { '-' } else { '+' })?;
            } else if a < 0.0 {
                write!(f, "-")?;
            }
            let m = a.abs();
            match i {
                0 => write!(f, "{}", Num(m))?,
                1 => write!(f, "{} s", Num(m))?,
                _ => write!(f, "{} s^{i}", Num(m))?,
            }
            first = false;
        }
        Ok(())
    }
}

impl std::ops::Add for &Poly {
    type Output = Poly;
    fn add(self, o: &Poly) -> Poly {
        let n = self.c.len().max(o.c.len());
        Poly::new(&(0..n).map(|i| self.coeff(i) + o.coeff(i)).collect::<Vec<_>>())
    }
}
impl std::ops::Sub for &Poly {
    type Output = Poly;
    fn sub(self, o: &Poly) -> Poly {
        let n = self.c.len().max(o.c.len());
        Poly::new(&(0..n).map(|i| self.coeff(i) - o.coeff(i)).collect::<Vec<_>>())
    }
}
impl std::ops::Mul for &Poly {
    type Output = Poly;
    fn mul(self, o: &Poly) -> Poly {
        let mut c = vec![0.0; self.c.len() + o.c.len() - 1];
        for (i, &a) in self.c.iter().enumerate() {
            for (j, &b) in o.c.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly::new(&c)
    }
}

/// Routh table of `p` (rows from `s^n` down to `s^0`).
pub fn routh_table(p: &Poly) -> Vec<Vec<f64>> {
    let n = p.degree();
    let d: Vec<f64> = p.coeffs().iter().rev().copied().collect(); // descending
    let w = n / 2 + 1;
    let mut rows = vec![vec![0.0; w]; n + 1];
    for (j, x) in d.iter().enumerate() {
        rows[j % 2][j / 2] = *x;
    }
    for i in 2..=n {
        let (a, b) = (rows[i - 2].clone(), rows[i - 1].clone());
        for j in 0..w - 1 {
            rows[i][j] = if b[0] != 0.0 { (b[0] * a[j + 1] - a[0] * b[j + 1]) / b[0] } else { f64::NAN };
        }
    }
    rows
}

fn routh(p: &Poly) -> Result<(), RouthViolation> {
    let sign = p.leading().signum();
    for (i, &a) in p.coeffs().iter().enumerate() {
        if !(a * sign > 0.0) {
            return Err(RouthViolation::Coefficient { index: i, value: a * sign });
        }
    }
    let table = routh_table(&p.scale(sign));
    let first: Vec<f64> = table.iter().map(|r| r[0]).collect();
    let sign_changes = first.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
    let n = p.degree();
    for (row, &v) in first.iter().enumerate() {
        if !(v > 0.0) {
            return Err(RouthViolation::FirstColumn { power: n - row, value: v, sign_changes });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_and_evaluation() {
        let p = Poly::from_descending(&[1.0, -3.0, 2.0]); // (s-1)(s-2)
        assert_eq!(p.coeffs(), &[2.0, -3.0, 1.0]);
        assert_eq!(p.eval(3.0), 2.0);
        let q = &Poly::new(&[-1.0, 1.0]) * &Poly::new(&[-2.0, 1.0]);
        assert_eq!(q, p);
        let (d, r) = p.div_rem(&Poly::new(&[-1.0, 1.0]));
        assert_eq!(d, Poly::new(&[-2.0, 1.0]));
        assert!(r.is_zero());
        assert_eq!(p.derivative(), Poly::new(&[-3.0, 2.0]));
        assert_eq!(Poly::new(&[1.0, 1.0, 1.0]).compose_scale(2.0), Poly::new(&[1.0, 2.0, 4.0]));
        assert_eq!(format!("{p}"), "1 s^2 - 3 s + 2");
    }

    #[test]
    fn roots_of_a_known_quartic() {
        // (s+1)(s+2)(s²+2s+5): roots -1, -2, -1±2i
        let p = &(&Poly::new(&[1.0, 1.0]) * &Poly::new(&[2.0, 1.0])) * &Poly::new(&[5.0, 2.0, 1.0]);
        let r = p.roots().unwrap();
        assert_eq!(r.len(), 4);
        let want =
            [Complex::new(-2.0, 0.0), Complex::new(-1.0, -2.0), Complex::new(-1.0, 0.0), Complex::new(-1.0, 2.0)];
        for b in want {
            let d = r.iter().map(|a| (a - b).norm()).fold(f64::INFINITY, f64::min);
            assert!(d < 1e-10, "root {b} missing from {r:?}");
        }
    }

    #[test]
    fn routh_agrees_with_roots_and_names_the_violation() {
        assert_eq!(Poly::from_descending(&[1.0, 2.0, 3.0, 1.0]).routh(), Ok(()));
        // s³ + s² + s + 2: a2 a1 = 1 < a0 a3 = 2 → unstable, two RHP roots.
        let p = Poly::from_descending(&[1.0, 1.0, 1.0, 2.0]);
        let e = p.routh().unwrap_err();
        assert!(matches!(e, RouthViolation::FirstColumn { power: 1, sign_changes: 2, .. }), "{e:?}");
        assert_eq!(p.roots().unwrap().iter().filter(|z| z.re > 0.0).count(), 2);
        let e = Poly::from_descending(&[1.0, -1.0, 1.0]).routh().unwrap_err();
        assert_eq!(e, RouthViolation::Coefficient { index: 1, value: -1.0 });
    }
}
