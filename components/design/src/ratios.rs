//! Characteristic ratios (000 eq. 16) and their inverse.
//!
//! For `p(s) = a_n sⁿ + … + a_1 s + a_0` (eq. 15):
//!
//! ```text
//! γ_i = a_i² / (a_{i−1} a_{i+1}),   i = 1 … n−1                                   (eq. 16)
//! ```
//!
//! Inverse (the parametrization used by the characteristic-ratio assignment, [`crate::cra`]): with the
//! "equivalent time constant" `τ = a_1/a_0`, the recursion `a_{i+1}/a_i = (a_i/a_{i−1})/γ_i` gives
//!
//! ```text
//! a_i = a_0 τ^i c_i,    c_0 = c_1 = 1,   c_i = 1 / Π_{j=1}^{i−1} γ_j^{i−j}
//! ```
//!
//! so every polynomial with non-zero coefficients and prescribed `γ_1..γ_k` has `a_0..a_{k+1}` of this form,
//! and the roots of `Σ c_i (τ s)^i` scale as `1/τ`: the ratios fix the pole *pattern*, `τ` its time scale.
//! All-pole `a_0/p(s)` has a monotonically decreasing magnitude response when every `γ_i > 2` (000 Sect. III).

use crate::error::DesignError;
use crate::poly::Poly;

/// `γ_1 … γ_{n−1}` of `p` (eq. 16); empty for degree < 2. An undefined ratio (zero neighbour) is an error.
pub fn characteristic_ratios(p: &Poly) -> Result<Vec<f64>, DesignError> {
    let n = p.degree();
    (1..n.max(1))
        .map(|i| {
            let (lo, hi) = (p.coeff(i - 1), p.coeff(i + 1));
            if lo == 0.0 || hi == 0.0 {
                return Err(DesignError::ZeroCoefficient { index: i, zero: if lo == 0.0 { i - 1 } else { i + 1 } });
            }
            Ok(p.coeff(i).powi(2) / (lo * hi))
        })
        .collect()
}

/// `c_0 … c_{k+1}` of the inverse map for ratios `γ_1..γ_k`: `c_i = 1/Π_{j=1}^{i−1} γ_j^{i−j}`.
pub fn ratio_shape(gammas: &[f64]) -> Vec<f64> {
    let mut c = vec![1.0, 1.0];
    let mut r = 1.0; // a_{i+1}/(τ a_i) = 1/(γ_1 … γ_i)
    for &g in gammas {
        r /= g;
        let last = *c.last().unwrap_or(&1.0);
        c.push(last * r);
    }
    c
}

/// The polynomial `a_0 Σ_{i=0}^{k+1} c_i (τ s)^i` with ratios `γ_1..γ_k` (degree `k + 1`).
pub fn polynomial_from_ratios(a0: f64, tau: f64, gammas: &[f64]) -> Poly {
    let c: Vec<f64> = ratio_shape(gammas).iter().enumerate().map(|(i, &c)| a0 * c * tau.powi(i as i32)).collect();
    Poly::new(&c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loops::{characteristic, Controller};
    use crate::normalize::Gains;

    fn close(a: &[f64], b: &[f64], what: &str) {
        assert_eq!(a.len(), b.len(), "{what}");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() < 1e-13 * y.abs().max(1.0), "{what} γ_{}: {x} vs {y}", i + 1);
        }
    }

    #[test]
    fn generic_ratios_equal_printed_closed_forms() {
        let (q, kp, ki, kd, td) = (0.43, 0.91, 0.23, -0.37, 0.17);
        // IP, eqs. 18–20 (eq. 19 prints K_n for K_p).
        let ip = characteristic(Controller::Ip, q, &Gains { kp, ki, ..Default::default() });
        let printed = [kp * kp / (ki * (1.0 + ki)), (1.0 + ki).powi(2) / (kp * kp), kp * kp / (q * (1.0 + ki))];
        close(&characteristic_ratios(&ip).unwrap(), &printed, "IP eqs. 18-20");
        // m-IP, eqs. 24–27 (eqs. 25, 27 print K_n for K_p).
        let mip = characteristic(Controller::Mip, q, &Gains { kp, ki, td, ..Default::default() });
        let printed = [
            kp * kp / (ki * (1.0 + ki)),
            (1.0 + ki).powi(2) / (kp * (kp + td)),
            (td + kp).powi(2) / (q * (1.0 + ki)),
            q / (td * (td + kp)),
        ];
        close(&characteristic_ratios(&mip).unwrap(), &printed, "m-IP eqs. 24-27");
        // m-IPD, eqs. 43–46.
        let mipd = characteristic(Controller::Mipd, q, &Gains { kp, ki, kd, td });
        let a2 = 1.0 + ki + kd;
        let printed = [
            kp * kp / (ki * a2),
            a2 * a2 / (kp * (td + kp)),
            (td + kp).powi(2) / ((q + kd) * a2),
            (q + kd).powi(2) / (td * q * (td + kp)),
        ];
        close(&characteristic_ratios(&mipd).unwrap(), &printed, "m-IPD eqs. 43-46");
    }

    #[test]
    fn inverse_map_reproduces_the_ratios() {
        let g = [2.5, 2.0, 2.0, 2.0];
        // c_i for the CDM standard form: 1, 1, 1/2.5, 1/12.5, 1/125, 1/2500.
        close(&ratio_shape(&g), &[1.0, 1.0, 0.4, 0.08, 0.008, 0.0004], "c_i");
        let p = polynomial_from_ratios(0.3, 4.2, &g);
        assert_eq!(p.degree(), 5);
        assert!((p.coeff(1) / p.coeff(0) - 4.2).abs() < 1e-14);
        close(&characteristic_ratios(&p).unwrap(), &g, "round trip");
    }

    #[test]
    fn undefined_ratios_are_errors() {
        assert_eq!(characteristic_ratios(&Poly::new(&[1.0, 2.0])).unwrap(), Vec::<f64>::new());
        let p = Poly::from_descending(&[1.0, 2.0, 0.0, 1.0]); // a_1 = 0
        assert_eq!(characteristic_ratios(&p), Err(DesignError::ZeroCoefficient { index: 2, zero: 1 }));
    }
}
