//! Rational transfer functions `num(s) / den(s)` (SISO, continuous).

use crate::poly::Poly;
use nalgebra::Complex;
use serde::{Deserialize, Serialize};

/// A continuous-time SISO transfer function.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tf {
    pub num: Poly,
    pub den: Poly,
}

impl Tf {
    pub fn new(num: Poly, den: Poly) -> Self {
        Tf { num, den }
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
    /// Poles: roots of the denominator.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        self.den.roots()
    }
    /// Zeros: roots of the numerator.
    pub fn zeros(&self) -> Vec<Complex<f64>> {
        self.num.roots()
    }
}
