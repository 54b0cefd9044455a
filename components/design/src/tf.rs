//! Rational transfer functions `num(s) / den(s)` (SISO, continuous): evaluation, composition,
//! a state-space realization, and exact step/impulse responses. Frequency-domain tools
//! (H∞ norm, bandwidth) are in [`crate::freq`].
//!
//! # Realization
//! A proper `G = num/den` (`deg num ≤ n = deg den`) is written with `den` monic,
//! `den = sⁿ + a_{n−1}sⁿ⁻¹ + … + a₀`, `D = b_n` (the direct feedthrough) and
//! `num − D·den = c_{n−1}sⁿ⁻¹ + … + c₀`; the controllable canonical form is
//!
//! ```text
//! A = [0 1 0 …; 0 0 1 …; …; −a₀ −a₁ … −a_{n−1}],  B = e_n,  C = [c₀ c₁ … c_{n−1}],  D = b_n.
//! ```
//!
//! # Time responses (exact)
//! A step input is constant, so zero-order-hold stepping is exact: with
//! `exp([[A, B], [0, 0]] h) = [[Φ, Γ], [0, 1]]` (nalgebra's Padé matrix exponential with scaling and
//! squaring), `x_{k+1} = Φ x_k + Γ`, `y_k = C x_k + D`, `x₀ = 0`. The impulse response of a strictly
//! proper `G` is the free response from `x(0⁺) = B`: `y_k = C Φᵏ B`. The only error is the
//! matrix exponential's (≈ machine precision) and its accumulation over the steps.

use crate::error::DesignError;
use crate::poly::Poly;
use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};
use torsion_core::Num;

/// Largest number of samples a time response may produce.
pub const MAX_SAMPLES: usize = 10_000_000;

/// A continuous-time SISO transfer function.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tf {
    /// Numerator `num(s)`.
    pub num: Poly,
    /// Denominator `den(s)`.
    pub den: Poly,
}

/// A controllable-canonical state-space realization `ẋ = A x + B u`, `y = C x + D u`.
#[derive(Debug, Clone, PartialEq)]
pub struct Realization {
    /// `A` (n×n, companion form of the monic `den`).
    pub a: DMatrix<f64>,
    /// `B = e_n`.
    pub b: DVector<f64>,
    /// `C = [c₀ … c_{n−1}]`, the coefficients of `num − D·den` (with `den` made monic).
    pub c: DVector<f64>,
    /// `D = b_n`, the direct feedthrough.
    pub d: f64,
}

impl Tf {
    /// `num(s)/den(s)` (not checked or reduced).
    pub fn new(num: Poly, den: Poly) -> Self {
        Tf { num, den }
    }
    /// A constant gain `k`.
    pub fn gain(k: f64) -> Self {
        Tf::new(Poly::constant(k), Poly::constant(1.0))
    }
    /// Value at complex `s`.
    pub fn eval(&self, s: Complex<f64>) -> Complex<f64> {
        self.num.eval_c(s) / self.den.eval_c(s)
    }
    /// Frequency response at `ω` (rad/s): `G(iω)`.
    pub fn freq(&self, w: f64) -> Complex<f64> {
        self.eval(Complex::new(0.0, w))
    }
    /// `G(0)` (infinite for a pole at the origin).
    pub fn dc_gain(&self) -> f64 {
        self.num.coeff(0) / self.den.coeff(0)
    }
    /// Poles: roots of the denominator ([`crate::roots`]).
    pub fn poles(&self) -> Result<Vec<Complex<f64>>, DesignError> {
        self.den.roots()
    }
    /// Zeros: roots of the numerator ([`crate::roots`]).
    pub fn zeros(&self) -> Result<Vec<Complex<f64>>, DesignError> {
        self.num.roots()
    }

    /// `Ok` when the denominator is nonzero and all coefficients are finite.
    pub fn check(&self) -> Result<(), DesignError> {
        let bad = |p: &Poly| p.coeffs().iter().any(|c| !c.is_finite());
        if self.den.is_zero() || bad(&self.num) || bad(&self.den) {
            return Err(DesignError::Invalid {
                what: "transfer function",
                why: format!("({}) / ({}) (allowed: finite coefficients, nonzero denominator)", self.num, self.den),
            });
        }
        Ok(())
    }
    /// `Ok` when [`Tf::check`] passes and `deg num ≤ deg den`.
    pub fn check_proper(&self) -> Result<(), DesignError> {
        self.check()?;
        if !self.num.is_zero() && self.num.degree() > self.den.degree() {
            return Err(DesignError::Improper { num: self.num.degree(), den: self.den.degree() });
        }
        Ok(())
    }
    /// `Ok` when proper and every pole has `Re < 0` (Routh–Hurwitz on the denominator; the
    /// offending pole is named from [`crate::roots`]).
    pub fn check_stable(&self) -> Result<(), DesignError> {
        self.check_proper()?;
        if self.den.degree() == 0 || self.den.routh().is_ok() {
            return Ok(());
        }
        let p = self.poles()?.into_iter().max_by(|a, b| a.re.total_cmp(&b.re)).unwrap_or_default();
        Err(DesignError::Unstable { re: p.re, im: p.im })
    }
    /// Same function with a monic denominator.
    pub fn monic(&self) -> Tf {
        let l = self.den.leading();
        Tf::new(self.num.scale(1.0 / l), self.den.scale(1.0 / l))
    }
    /// Cancels the common roots at `s = 0` exactly: strips the low-order coefficients that are
    /// exactly zero in **both** polynomials (e.g. `S_l^ol(s)·W(s)` of 001 eq. 22).
    pub fn cancel_origin(&self) -> Tf {
        let zeros = |p: &Poly| p.coeffs().iter().take_while(|&&c| c == 0.0).count();
        let m = if self.num.is_zero() { 0 } else { zeros(&self.num).min(zeros(&self.den)) };
        Tf::new(Poly::new(&self.num.coeffs()[m..]), Poly::new(&self.den.coeffs()[m..]))
    }
    /// `k·G`.
    pub fn scale(&self, k: f64) -> Tf {
        Tf::new(self.num.scale(k), self.den.clone())
    }
    /// Series connection `G·H` (no cancellation).
    pub fn series(&self, h: &Tf) -> Tf {
        Tf::new(&self.num * &h.num, &self.den * &h.den)
    }
    /// Parallel connection `G + H`.
    pub fn parallel(&self, h: &Tf) -> Tf {
        Tf::new(&(&self.num * &h.den) + &(&h.num * &self.den), &self.den * &h.den)
    }
    /// Negative feedback `G/(1 + G H)` (`H` in the feedback path; no cancellation).
    pub fn feedback(&self, h: &Tf) -> Tf {
        Tf::new(&self.num * &h.den, &(&self.den * &h.den) + &(&self.num * &h.num))
    }

    /// The controllable canonical realization (module doc); requires a proper `G`.
    pub fn realization(&self) -> Result<Realization, DesignError> {
        self.check_proper()?;
        let g = self.monic();
        let n = g.den.degree();
        let d = g.num.coeff(n);
        let rest = &g.num - &g.den.scale(d);
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n.saturating_sub(1) {
            a[(i, i + 1)] = 1.0;
        }
        for j in 0..n {
            a[(n - 1, j)] = -g.den.coeff(j);
        }
        let mut b = DVector::zeros(n);
        if n > 0 {
            b[n - 1] = 1.0;
        }
        let c = DVector::from_iterator(n, (0..n).map(|j| rest.coeff(j)));
        Ok(Realization { a, b, c, d })
    }

    /// Exact unit-step response at `t_k = k·dt`, `k = 0..=⌊t_end/dt⌋` (module doc).
    pub fn step(&self, t_end: f64, dt: f64) -> Result<(Vec<f64>, Vec<f64>), DesignError> {
        let (n_steps, ss, phi, gam) = self.stepper(t_end, dt)?;
        let mut x = DVector::zeros(ss.a.nrows());
        let (mut t, mut y) = (Vec::with_capacity(n_steps + 1), Vec::with_capacity(n_steps + 1));
        for k in 0..=n_steps {
            t.push(k as f64 * dt);
            y.push(ss.c.dot(&x) + ss.d);
            x = &phi * &x + &gam;
        }
        Ok((t, y))
    }

    /// Exact impulse response `y(t) = C e^{At} B` at `t_k = k·dt` of a **strictly** proper `G`.
    pub fn impulse(&self, t_end: f64, dt: f64) -> Result<(Vec<f64>, Vec<f64>), DesignError> {
        let (n_steps, ss, phi, _) = self.stepper(t_end, dt)?;
        if ss.d != 0.0 {
            return Err(DesignError::Invalid {
                what: "transfer function for an impulse response",
                why: format!("direct feedthrough D = {} (allowed: strictly proper, D = 0)", Num(ss.d)),
            });
        }
        let mut x = ss.b.clone();
        let (mut t, mut y) = (Vec::with_capacity(n_steps + 1), Vec::with_capacity(n_steps + 1));
        for k in 0..=n_steps {
            t.push(k as f64 * dt);
            y.push(ss.c.dot(&x));
            x = &phi * &x;
        }
        Ok((t, y))
    }

    /// Checks `t_end`, `dt`; returns the step count, the realization and the ZOH pair `(Φ, Γ)`.
    fn stepper(&self, t_end: f64, dt: f64) -> Result<(usize, Realization, DMatrix<f64>, DVector<f64>), DesignError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DesignError::out_of_range("dt", dt, "finite and > 0"));
        }
        if !(t_end.is_finite() && t_end >= 0.0) {
            return Err(DesignError::out_of_range("t_end", t_end, "finite and ≥ 0"));
        }
        let n_steps = (t_end / dt * (1.0 + 1e-12)).floor();
        if n_steps >= MAX_SAMPLES as f64 {
            return Err(DesignError::out_of_range("t_end/dt", t_end / dt, "< 10^7 samples"));
        }
        let ss = self.realization()?;
        let n = ss.a.nrows();
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(&ss.a * dt));
        m.view_mut((0, n), (n, 1)).copy_from(&(&ss.b * dt));
        let e = crate::expm::expm(&m)?;
        let phi = e.view((0, 0), (n, n)).into_owned();
        let gam = DVector::from_iterator(n, (0..n).map(|i| e[(i, n)]));
        Ok((n_steps as usize, ss, phi, gam))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn composition_matches_pointwise_algebra() {
        let g = Tf::new(Poly::new(&[1.0, 2.0]), Poly::new(&[3.0, 1.0, 1.0]));
        let h = Tf::new(Poly::new(&[2.0]), Poly::new(&[1.0, 0.5]));
        let s = Complex::new(0.3, 1.7);
        let (gs, hs) = (g.eval(s), h.eval(s));
        assert!((g.series(&h).eval(s) - gs * hs).norm() < 1e-14);
        assert!((g.parallel(&h).eval(s) - (gs + hs)).norm() < 1e-14);
        assert!((g.feedback(&h).eval(s) - gs / (1.0 + gs * hs)).norm() < 1e-14);
        assert!((g.scale(-2.0).eval(s) + 2.0 * gs).norm() < 1e-14);
        assert!((g.monic().eval(s) - gs).norm() < 1e-14);
    }

    #[test]
    fn cancel_origin_removes_only_common_zeros_at_origin() {
        // s²(s+1) / (s (s+2)) → s(s+1)/(s+2)
        let g = Tf::new(Poly::new(&[0.0, 0.0, 1.0, 1.0]), Poly::new(&[0.0, 2.0, 1.0]));
        let c = g.cancel_origin();
        assert_eq!(c.num, Poly::new(&[0.0, 1.0, 1.0]));
        assert_eq!(c.den, Poly::new(&[2.0, 1.0]));
    }

    #[test]
    fn step_of_second_order_is_the_analytic_response() {
        // G = ω²/(s² + 2ξω s + ω²), ξ = 0.3, ω = 2: y = 1 − e^{−ξωt}(cos ω_d t + ξ/√(1−ξ²) sin ω_d t).
        let (xi, w): (f64, f64) = (0.3, 2.0);
        let g = Tf::new(Poly::constant(w * w), Poly::new(&[w * w, 2.0 * xi * w, 1.0]));
        let (t, y) = g.step(10.0, 0.01).unwrap();
        assert_eq!(t.len(), 1001);
        let wd = w * (1.0 - xi * xi).sqrt();
        for (&t, &y) in t.iter().zip(&y) {
            let e = 1.0 - (-xi * w * t).exp() * ((wd * t).cos() + xi / (1.0 - xi * xi).sqrt() * (wd * t).sin());
            assert!((y - e).abs() < 1e-12, "t = {t}: {y} vs {e}");
        }
        // Impulse = derivative of the step: (ω/√(1−ξ²)) e^{−ξωt} sin ω_d t.
        let (t, y) = g.impulse(5.0, 0.05).unwrap();
        for (&t, &y) in t.iter().zip(&y) {
            let e = w / (1.0 - xi * xi).sqrt() * (-xi * w * t).exp() * (wd * t).sin();
            assert!((y - e).abs() < 1e-12, "t = {t}: {y} vs {e}");
        }
    }

    #[test]
    fn step_with_feedthrough_and_integrator() {
        // (s + 2)/(s + 1): y = 2 − e^{−t} (y(0) = D = 1); 1/s: y = t.
        let g = Tf::new(Poly::new(&[2.0, 1.0]), Poly::new(&[1.0, 1.0]));
        let (t, y) = g.step(3.0, 0.1).unwrap();
        assert!(t.iter().zip(&y).all(|(t, y)| (y - (2.0 - (-t).exp())).abs() < 1e-13));
        let (t, y) = Tf::new(Poly::constant(1.0), Poly::s()).step(2.0, 0.25).unwrap();
        assert!(t.iter().zip(&y).all(|(t, y)| (y - t).abs() < 1e-13));
        assert!(g.impulse(1.0, 0.1).is_err()); // D ≠ 0: impulse has a Dirac part
        assert_eq!(Tf::gain(3.0).step(0.2, 0.1).unwrap().1, vec![3.0; 3]);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let g = Tf::new(Poly::constant(1.0), Poly::new(&[1.0, 1.0]));
        assert!(matches!(g.step(1.0, 0.0), Err(DesignError::OutOfRange { name: "dt", .. })));
        assert!(matches!(g.step(f64::NAN, 0.1), Err(DesignError::OutOfRange { name: "t_end", .. })));
        assert!(g.step(1e9, 1e-3).is_err());
        let improper = Tf::new(Poly::new(&[0.0, 0.0, 1.0]), Poly::new(&[1.0, 1.0]));
        assert_eq!(improper.step(1.0, 0.1).unwrap_err(), DesignError::Improper { num: 2, den: 1 });
        assert!(Tf::new(Poly::constant(1.0), Poly::constant(0.0)).check().is_err());
        assert!(Tf::new(Poly::new(&[f64::INFINITY]), Poly::constant(1.0)).check().is_err());
        let unstable = Tf::new(Poly::constant(1.0), Poly::new(&[-1.0, 1.0]));
        assert_eq!(unstable.check_stable().unwrap_err(), DesignError::Unstable { re: 1.0, im: 0.0 });
    }
}
