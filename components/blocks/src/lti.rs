//! Linear time-invariant state-space models and their discretization.
//!
//! Continuous model `ẋ = A x + B u`, `y = C x + D u`. The discrete models all
//! have the causal form
//!
//! ```text
//! x[k+1] = Ad x[k] + Bd u[k],     y[k] = Cd x[k] + Dd u[k]
//! ```
//!
//! with the methods (step `h`):
//! - [`Method::Zoh`] — exact for inputs held constant over the step:
//!   `[[Ad, Bd], [0, I]] = exp([[A, B], [0, 0]] h)` (augmented matrix exponential,
//!   Padé approximation with scaling and squaring in nalgebra, bounded for every argument by
//!   [`torsion_design::expm`]), `Cd = C`, `Dd = D`.
//! - [`Method::Tustin`] — bilinear `s = (2/h)(z − 1)/(z + 1)`: with `M = (I − A h/2)⁻¹`,
//!   `Ad = M (I + A h/2)`, `Bd = M B h`, `Cd = C M`, `Dd = D + C M B h/2`.
//! - [`Method::BackwardEuler`] — `s = (z − 1)/(z h)`: with `M = (I − A h)⁻¹`,
//!   `Ad = M`, `Bd = M² B h`, `Cd = C`, `Dd = D + C M B h` (state shifted by
//!   `M B h u[k]` to make the implicit update causal).
//! - [`Method::ForwardEuler`] — `s = (z − 1)/h`: `Ad = I + A h`, `Bd = B h`, `Cd = C`, `Dd = D`.
//!
//! Each discrete model's transfer function equals the continuous one with the
//! substitution of its method (tested below); ZOH matches the step-invariant
//! transform.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use torsion_core::BlockError;

/// Discretization method of a sampled linear model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Method {
    /// Zero-order hold (code 3): exact for inputs held over the step.
    Zoh,
    /// Tustin (bilinear, code 0).
    Tustin,
    /// Backward Euler (code 1).
    BackwardEuler,
    /// Forward Euler (code 2).
    ForwardEuler,
}

impl Method {
    /// All methods, in the order of their integer codes.
    pub const ALL: [Method; 4] = [Method::Tustin, Method::BackwardEuler, Method::ForwardEuler, Method::Zoh];

    /// Integer code used as a block parameter: 0 Tustin, 1 backward Euler, 2 forward Euler, 3 ZOH.
    pub fn code(self) -> u32 {
        Self::ALL.iter().position(|&m| m == self).unwrap_or(0) as u32
    }
    /// Method from its integer code.
    pub fn from_code(code: f64) -> Result<Method, BlockError> {
        Self::ALL.iter().enumerate().find(|(i, _)| *i as f64 == code).map(|(_, &m)| m).ok_or_else(|| {
            BlockError::out_of_range(
                "method",
                code,
                "0 (Tustin), 1 (backward Euler), 2 (forward Euler) or 3 (zero-order hold)",
            )
        })
    }
    /// Lower-case name for messages: `zoh`, `tustin`, `backward_euler`, `forward_euler`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Zoh => "zoh",
            Method::Tustin => "tustin",
            Method::BackwardEuler => "backward_euler",
            Method::ForwardEuler => "forward_euler",
        }
    }
}

/// Continuous state-space model.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// `A` (n×n).
    pub a: DMatrix<f64>,
    /// `B` (n×m).
    pub b: DMatrix<f64>,
    /// `C` (p×n).
    pub c: DMatrix<f64>,
    /// `D` (p×m).
    pub d: DMatrix<f64>,
}

/// Discrete state-space model `x[k+1] = Ad x[k] + Bd u[k]`, `y[k] = Cd x[k] + Dd u[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Discrete {
    /// `Ad` (n×n).
    pub ad: DMatrix<f64>,
    /// `Bd` (n×m).
    pub bd: DMatrix<f64>,
    /// `Cd` (p×n).
    pub cd: DMatrix<f64>,
    /// `Dd` (p×m).
    pub dd: DMatrix<f64>,
    /// Step `h` (s).
    pub h: f64,
}

impl StateSpace {
    /// Check dimensions: A n×n, B n×m, C p×n, D p×m.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> Result<Self, BlockError> {
        let n = a.nrows();
        let ok = a.ncols() == n && b.nrows() == n && c.ncols() == n && d.nrows() == c.nrows() && d.ncols() == b.ncols();
        if !ok {
            return Err(BlockError::Other(format!(
                "state-space dimensions do not fit: A {}x{}, B {}x{}, C {}x{}, D {}x{}",
                a.nrows(),
                a.ncols(),
                b.nrows(),
                b.ncols(),
                c.nrows(),
                c.ncols(),
                d.nrows(),
                d.ncols()
            )));
        }
        Ok(StateSpace { a, b, c, d })
    }

    /// Number of states `n`.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// Discretize with step `h > 0` by `method`.
    pub fn discretize(&self, h: f64, method: Method) -> Result<Discrete, BlockError> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(BlockError::out_of_range("h", h, "finite real in (0, inf)"));
        }
        let n = self.states();
        let m = self.b.ncols();
        let eye = DMatrix::<f64>::identity(n, n);
        let singular =
            || BlockError::Other(format!("{} discretization: I - A h is singular at h = {h}", method.name()));
        let (ad, bd, cd, dd) = match method {
            Method::Zoh => {
                let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
                aug.view_mut((0, 0), (n, n)).copy_from(&(&self.a * h));
                aug.view_mut((0, n), (n, m)).copy_from(&(&self.b * h));
                let e = torsion_design::expm::expm(&aug)
                    .map_err(|e| BlockError::Other(format!("ZOH discretization at h = {h}: {e}")))?;
                (
                    e.view((0, 0), (n, n)).into_owned(),
                    e.view((0, n), (n, m)).into_owned(),
                    self.c.clone(),
                    self.d.clone(),
                )
            }
            Method::Tustin => {
                let mm = (&eye - &self.a * (h / 2.0)).try_inverse().ok_or_else(singular)?;
                let ad = &mm * (&eye + &self.a * (h / 2.0));
                let bd = &mm * &self.b * h;
                let cd = &self.c * &mm;
                let dd = &self.d + &self.c * &mm * &self.b * (h / 2.0);
                (ad, bd, cd, dd)
            }
            Method::BackwardEuler => {
                let mm = (&eye - &self.a * h).try_inverse().ok_or_else(singular)?;
                let bd = &mm * &mm * &self.b * h;
                let dd = &self.d + &self.c * &mm * &self.b * h;
                (mm, bd, self.c.clone(), dd)
            }
            Method::ForwardEuler => (&eye + &self.a * h, &self.b * h, self.c.clone(), self.d.clone()),
        };
        let all_finite = ad.iter().chain(bd.iter()).chain(cd.iter()).chain(dd.iter()).all(|x| x.is_finite());
        if !all_finite {
            return Err(BlockError::Other(format!(
                "{} discretization at h = {h} gave non-finite matrices",
                method.name()
            )));
        }
        Ok(Discrete { ad, bd, cd, dd, h })
    }
}

impl Discrete {
    /// Output `y[k] = Cd x + Dd u` into `y`.
    pub fn output(&self, x: &[f64], u: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            let mut s = 0.0;
            for (j, xj) in x.iter().enumerate() {
                s += self.cd[(i, j)] * xj;
            }
            for (j, uj) in u.iter().enumerate() {
                s += self.dd[(i, j)] * uj;
            }
            *yi = s;
        }
    }
    /// State update `x ← Ad x + Bd u` (in place, via `scratch` of the same length as `x`).
    pub fn advance(&self, x: &mut [f64], u: &[f64], scratch: &mut [f64]) {
        for (i, si) in scratch.iter_mut().enumerate() {
            let mut s = 0.0;
            for (j, xj) in x.iter().enumerate() {
                s += self.ad[(i, j)] * xj;
            }
            for (j, uj) in u.iter().enumerate() {
                s += self.bd[(i, j)] * uj;
            }
            *si = s;
        }
        x.copy_from_slice(scratch);
    }
    /// Spectral radius bound check: true when every eigenvalue of Ad lies strictly inside the unit circle.
    pub fn is_stable(&self) -> bool {
        self.ad.complex_eigenvalues().iter().all(|l| l.norm() < 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    /// Transfer function value `C (zI − A)⁻¹ B + D` of a SISO discrete model at complex `z`.
    fn tf_discrete(d: &Discrete, z: Complex<f64>) -> Complex<f64> {
        let n = d.ad.nrows();
        let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
            (if i == j { z } else { Complex::new(0.0, 0.0) }) - Complex::new(d.ad[(i, j)], 0.0)
        });
        let inv = m.try_inverse().unwrap();
        let b = d.bd.map(|x| Complex::new(x, 0.0));
        let c = d.cd.map(|x| Complex::new(x, 0.0));
        (c * inv * b)[(0, 0)] + d.dd[(0, 0)]
    }

    /// Second-order test model G(s) = (s + 3) / (s² + 0.4 s + 4), controllable canonical form.
    fn model() -> StateSpace {
        StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.4]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[3.0, 1.0]),
            DMatrix::from_row_slice(1, 1, &[0.0]),
        )
        .unwrap()
    }

    fn g(s: Complex<f64>) -> Complex<f64> {
        (s + 3.0) / (s * s + 0.4 * s + 4.0)
    }

    #[test]
    fn substitution_methods_match_their_s_to_z_maps() {
        let h = 0.05;
        for z in [Complex::new(0.3, 0.8), Complex::new(-0.5, 0.2), Complex::new(1.7, -0.4)] {
            let cases = [
                (Method::Tustin, (z - 1.0) / (z + 1.0) * (2.0 / h)),
                (Method::BackwardEuler, (z - 1.0) / (z * h)),
                (Method::ForwardEuler, (z - 1.0) / h),
            ];
            for (method, s) in cases {
                let d = model().discretize(h, method).unwrap();
                let err = (tf_discrete(&d, z) - g(s)).norm();
                assert!(err < 1e-12, "{method:?} at z = {z}: |Gd(z) - G(s(z))| = {err}");
            }
        }
    }

    #[test]
    fn zoh_is_exact_for_a_held_input_first_order_lag() {
        // ẋ = -a x + u, held u = 1: x(t) = (1 - e^{-a t}) / a.
        let a = 2.5;
        let ss = StateSpace::new(
            DMatrix::from_element(1, 1, -a),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 0.0),
        )
        .unwrap();
        let d = ss.discretize(0.1, Method::Zoh).unwrap();
        let (mut x, mut s) = ([0.0], [0.0]);
        for k in 1..=30 {
            d.advance(&mut x, &[1.0], &mut s);
            let t = 0.1 * k as f64;
            assert!((x[0] - (1.0 - (-a * t).exp()) / a).abs() < 1e-14);
        }
    }

    #[test]
    fn methods_round_trip_through_their_codes_and_reject_others() {
        for m in Method::ALL {
            assert_eq!(Method::from_code(m.code() as f64).unwrap(), m);
        }
        let e = Method::from_code(7.0).unwrap_err().to_string();
        assert!(e.contains("method = 7") && e.contains("Tustin"), "{e}");
        assert!(model().discretize(0.0, Method::Zoh).is_err());
        assert!(model().discretize(f64::NAN, Method::Tustin).is_err());
    }

    #[test]
    fn forward_euler_of_a_fast_pole_is_unstable_where_tustin_is_not() {
        // pole at -3000 rad/s, h = 1 ms: forward Euler maps it to 1 - 3 = -2.
        let ss = StateSpace::new(
            DMatrix::from_element(1, 1, -3000.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 0.0),
        )
        .unwrap();
        assert!(!ss.discretize(1e-3, Method::ForwardEuler).unwrap().is_stable());
        for m in [Method::Tustin, Method::BackwardEuler, Method::Zoh] {
            assert!(ss.discretize(1e-3, m).unwrap().is_stable(), "{m:?}");
        }
    }
}
