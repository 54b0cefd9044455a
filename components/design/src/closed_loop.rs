//! Closed loops of the 2DoF PI/PID speed controller with the two-mass plant (001 eqs. 12–14, 22, 24, 25).
//!
//! # Controller (001 eq. 25; eq. 12 for `K_d = 0`)
//! ```text
//! T_m = K_p (w_p ω* − ω_m) + (K_i/s)(ω* − ω_m) + (K_d s/(τ s + 1))(w_d ω* − ω_m)
//!     = (r_n(s) ω* − c_n(s) ω_m) / c_d(s)
//! c_d = s (τ s + 1),  c_n = (K_p τ + K_d) s² + (K_p + K_i τ) s + K_i,
//! r_n = (w_p K_p τ + w_d K_d) s² + (w_p K_p + K_i τ) s + K_i
//! ```
//! For `K_d = 0` the common factor `(τ s + 1)` is dropped (`c_d = s`, `c_n = K_p s + K_i`,
//! `r_n = w_p K_p s + K_i`); `τ = 0` with `K_d ≠ 0` is the ideal derivative.
//!
//! # Loops (derived from eq. 3; plant `P1 = n₁/(sΔ)`, `P2 = (bs+k)/(sΔ)`, `P_ll = m_l/(sΔ)`)
//! ```text
//! a_cl = s Δ c_d + n₁ c_n                                   (characteristic polynomial)
//! P_m^cl = ω_m/ω* = n₁ r_n / a_cl                           (eq. 13)
//! P_l^cl = ω_l/ω* = (b s + k) r_n / a_cl                    (eq. 14)
//! S_l^cl = ω_l/T_l = (m_l c_d + s c_n) / a_cl               (eq. 22)
//! T = n₁ c_n / a_cl,  S = s Δ c_d / a_cl                    (motor-speed loop, eq. 24)
//! ```
//! `S_l^cl` uses `P_ll P1 − P2² = 1/Δ` (from `(Jm s²+bs+k)(Jl s²+bs+k) − (bs+k)² = s²Δ`):
//! `ω_l/T_l = (P_ll + C/Δ)/(1 + P1 C)`. For the normalized plant (eq. 11) every polynomial carries
//! the factor `r² − 1 = Jl`; [`normalized_loops`] returns all loops with a monic `a_cl`, so the
//! coefficients are those printed in eqs. 13, 14, 22.

use crate::error::DesignError;
use crate::poly::Poly;
use crate::tf::Tf;
use crate::twomass::{NormalizedPlant, TwoMass};
use serde::{Deserialize, Serialize};

/// The 2DoF PID of 001 eq. 25 (PI, eq. 12, when `kd = 0`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pid2Dof {
    /// Proportional gain `K_p` (N.m.s/rad; normalized `K̂_p` for [`normalized_loops`]).
    pub kp: f64,
    /// Integral gain `K_i` (N.m/rad; normalized `K̂_i`).
    pub ki: f64,
    /// Derivative gain `K_d` (N.m.s2/rad; normalized `K̂_d`); 0 for the PI.
    pub kd: f64,
    /// Derivative filter time constant `τ ≥ 0` (unused when `kd = 0`).
    pub tau: f64,
    /// Setpoint weight of the P part, `w_p ∈ [0, 1]`.
    pub wp: f64,
    /// Setpoint weight of the D part, `w_d ∈ [0, 1]`.
    pub wd: f64,
}

/// All closed loops of one plant and controller (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoops {
    /// Characteristic polynomial `a_cl`.
    pub a_cl: Poly,
    /// `P_m^cl = ω_m/ω*` (eq. 13).
    pub pm: Tf,
    /// `P_l^cl = ω_l/ω*` (eq. 14).
    pub pl: Tf,
    /// `S_l^cl = ω_l/T_l` (eq. 22).
    pub sl: Tf,
    /// Complementary sensitivity `T = P1 C/(1 + P1 C)` of the motor-speed loop (eq. 24).
    pub t: Tf,
    /// Sensitivity `S = 1/(1 + P1 C)`.
    pub s: Tf,
}

impl ClosedLoops {
    /// Routh–Hurwitz test of `a_cl`, naming the first violated condition.
    pub fn stability(&self) -> Result<(), crate::poly::RouthViolation> {
        self.a_cl.routh()
    }
}

impl Pid2Dof {
    /// The 2DoF PI of eq. 12.
    pub fn pi(kp: f64, ki: f64, wp: f64) -> Self {
        Pid2Dof { kp, ki, kd: 0.0, tau: 0.0, wp, wd: 0.0 }
    }
    /// The 2DoF PID of eq. 25.
    pub fn pid(kp: f64, ki: f64, kd: f64, tau: f64, wp: f64, wd: f64) -> Self {
        Pid2Dof { kp, ki, kd, tau, wp, wd }
    }
    /// Finite gains, `τ ≥ 0`, `w_p, w_d ∈ [0, 1]`.
    pub fn check(&self) -> Result<(), DesignError> {
        for (name, v) in [("Kp", self.kp), ("Ki", self.ki), ("Kd", self.kd)] {
            if !v.is_finite() {
                return Err(DesignError::out_of_range(name, v, "finite"));
            }
        }
        if !(self.tau.is_finite() && self.tau >= 0.0) {
            return Err(DesignError::out_of_range("tau", self.tau, "finite and ≥ 0"));
        }
        for (name, v) in [("wp", self.wp), ("wd", self.wd)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(DesignError::out_of_range(name, v, "0 ≤ w ≤ 1 (001 eqs. 12, 25)"));
            }
        }
        Ok(())
    }
    /// `(c_n, c_d, r_n)` of the module doc.
    pub fn polys(&self) -> (Poly, Poly, Poly) {
        let (kp, ki, kd, t) = (self.kp, self.ki, self.kd, self.tau);
        if kd == 0.0 {
            return (Poly::new(&[ki, kp]), Poly::s(), Poly::new(&[ki, self.wp * kp]));
        }
        (
            Poly::new(&[ki, kp + ki * t, kp * t + kd]),
            Poly::new(&[0.0, 1.0, t]),
            Poly::new(&[ki, self.wp * kp + ki * t, self.wp * kp * t + self.wd * kd]),
        )
    }
}

/// The closed loops of a physical two-mass plant (module doc).
pub fn closed_loops(plant: &TwoMass, c: &Pid2Dof) -> Result<ClosedLoops, DesignError> {
    c.check()?;
    let (cn, cd, rn) = c.polys();
    let sd = &Poly::s() * &plant.delta();
    let n1 = plant.motor_num();
    let a_cl = &(&sd * &cd) + &(&n1 * &cn);
    let tf = |num: Poly| Tf::new(num, a_cl.clone());
    Ok(ClosedLoops {
        pm: tf(&n1 * &rn),
        pl: tf(&plant.shaft_num() * &rn),
        sl: tf(&(&plant.load_num() * &cd) + &(&Poly::s() * &cn)),
        t: tf(&n1 * &cn),
        s: tf(&sd * &cd),
        a_cl,
    })
}

/// The closed loops of the normalized plant (eq. 11 inserted), all with a monic `a_cl`
/// (`s⁴ + a₃ s³ + a₂ s² + a₁ s + a₀` of eqs. 13–14 for the PI).
pub fn normalized_loops(plant: &NormalizedPlant, c: &Pid2Dof) -> Result<ClosedLoops, DesignError> {
    let l = closed_loops(&plant.two_mass(), c)?;
    let k = 1.0 / l.a_cl.leading();
    let m = |g: Tf| Tf::new(g.num.scale(k), g.den.scale(k));
    Ok(ClosedLoops { a_cl: l.a_cl.scale(k), pm: m(l.pm), pl: m(l.pl), sl: m(l.sl), t: m(l.t), s: m(l.s) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    fn close(a: &Poly, b: &Poly, tol: f64) -> bool {
        (0..=a.degree().max(b.degree())).all(|i| (a.coeff(i) - b.coeff(i)).abs() <= tol)
    }

    #[test]
    fn pi_loops_have_the_printed_coefficients_of_eqs_13_14_22() {
        let (r, xz, kp, ki, wp) = (3.0f64, 0.005, 6.41, 1.37, 0.5);
        let l = normalized_loops(&NormalizedPlant::new(r, xz).unwrap(), &Pid2Dof::pi(kp, ki, wp)).unwrap();
        let r2 = r * r;
        // eqs. 13–14: a3 = 2ξz r² + Kp, a2 = 2ξz Kp + r² + Ki, a1 = 2ξz Ki + Kp, a0 = Ki.
        let a = Poly::from_descending(&[1.0, 2.0 * xz * r2 + kp, 2.0 * xz * kp + r2 + ki, 2.0 * xz * ki + kp, ki]);
        assert!(close(&l.a_cl, &a, 1e-13), "{} vs {a}", l.a_cl);
        let rn = Poly::new(&[ki, wp * kp]);
        assert!(close(&l.pm.num, &(&rn * &Poly::new(&[1.0, 2.0 * xz, 1.0])), 1e-13)); // eq. 13
        assert!(close(&l.pl.num, &(&rn * &Poly::new(&[1.0, 2.0 * xz])), 1e-13)); // eq. 14
                                                                                 // eq. 22: S_l = s/(r²−1) · (s² + (2ξz(r²−1) + Kp)s + (r²−1+Ki)) / a_cl
        let sl = Poly::new(&[0.0, r2 - 1.0 + ki, 2.0 * xz * (r2 - 1.0) + kp, 1.0]).scale(1.0 / (r2 - 1.0));
        assert!(close(&l.sl.num, &sl, 1e-13), "{} vs {sl}", l.sl.num);
        // Unit DC gain of both reference loops, S + T = 1.
        assert!((l.pm.dc_gain() - 1.0).abs() < 1e-14 && (l.pl.dc_gain() - 1.0).abs() < 1e-14);
        let s = Complex::new(0.2, 0.9);
        assert!((l.s.eval(s) + l.t.eval(s) - 1.0).norm() < 1e-13);
    }

    #[test]
    fn loops_match_the_block_diagram_pointwise() {
        // PID with filter on a physical plant: compare to the algebra of eqs. 3 and 25 at complex s.
        let p = TwoMass::new(0.02, 0.05, 40.0, 0.01).unwrap();
        let c = Pid2Dof::pid(0.8, 12.0, 0.004, 0.002, 0.7, 0.3);
        let l = closed_loops(&p, &c).unwrap();
        let s = Complex::new(3.0, 45.0);
        let (p1, p2, pll) = (p.p1().eval(s), p.p2().eval(s), p.p_ll().eval(s));
        let cy = c.kp + c.ki / s + c.kd * s / (c.tau * s + 1.0);
        let cr = c.wp * c.kp + c.ki / s + c.wd * c.kd * s / (c.tau * s + 1.0);
        let pm = p1 * cr / (1.0 + p1 * cy);
        let pl = p2 * cr / (1.0 + p1 * cy);
        let sl = pll - p2 * cy * p2 / (1.0 + p1 * cy);
        for (got, want) in
            [(l.pm.eval(s), pm), (l.pl.eval(s), pl), (l.sl.eval(s), sl), (l.t.eval(s), p1 * cy / (1.0 + p1 * cy))]
        {
            assert!((got - want).norm() < 1e-11 * want.norm(), "{got} vs {want}");
        }
    }

    #[test]
    fn bad_controllers_are_errors() {
        let p = NormalizedPlant::new(2.0, 0.01).unwrap();
        for c in [
            Pid2Dof::pi(f64::NAN, 1.0, 1.0),
            Pid2Dof::pi(1.0, 1.0, 1.5),
            Pid2Dof::pid(1.0, 1.0, 1.0, -0.1, 1.0, 1.0),
            Pid2Dof::pid(1.0, 1.0, 1.0, 0.1, 1.0, -0.2),
        ] {
            assert!(matches!(normalized_loops(&p, &c), Err(DesignError::OutOfRange { .. })), "{c:?}");
        }
    }
}
