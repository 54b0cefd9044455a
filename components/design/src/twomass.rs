//! The two-mass plant — the one type of its physical parameters for both papers ([`TwoMass`]: inertia ratio,
//! resonance and antiresonance of 000 eqs. 2–5, transfer functions and damping of 001 eqs. 1–5) — and its
//! normalized form of 001 (eqs. 10–11). The normalization of 000 (eqs. 4–10) is in [`crate::normalize`].
//!
//! # Physical plant (001 eqs. 1–4)
//! Motor inertia `Jm` (kg.m2), load inertia `Jl` (kg.m2), shaft stiffness `k` (N.m/rad), shaft
//! damping `b` (N.m.s/rad); motor torque `T_m` and load torque `T_l` (N.m, positive when
//! accelerating), speeds `ω_m`, `ω_l` (rad/s). With `Δ(s) = Jm Jl s² + b(Jm+Jl) s + k(Jm+Jl)`:
//!
//! ```text
//! P1 = ω_m/T_m = (Jl s² + b s + k)/(s Δ),  P2 = ω_l/T_m = ω_m/T_l = (b s + k)/(s Δ),
//! P_ll = ω_l/T_l = (Jm s² + b s + k)/(s Δ)                                                 (eq. 3)
//! ω_z = √(k/Jl), ω_n = √(k(Jm+Jl)/(Jm Jl)), ξ_z = b/(2√(k Jl)), ξ = ξ_z r,
//! r = ω_n/ω_z = √(1 + Jl/Jm)                                                           (eqs. 4, 5)
//! ```
//!
//! # Normalization (001 eqs. 10–11)
//! Dividing eq. 3 by `Jl` and `Jm Jl` gives `P1(s) = (1/Jm)(1/s)(s² + 2ξ_z ω_z s + ω_z²)/(s² + 2ξ_z r² ω_z s + r² ω_z²)`
//! (since `b(Jm+Jl)/(Jm Jl) = 2ξ_z ω_z r²`). The time unit `1/ω_z` (`s = ω_z ŝ`) and the gain unit `1/(Jm ω_z)`
//! give `P1(s) = P̂1(s/ω_z)/(Jm ω_z)` with the normalized plant
//!
//! ```text
//! P̂1(ŝ) = (1/ŝ)(ŝ² + 2ξ_z ŝ + 1)/(ŝ² + 2ξ_z r² ŝ + r²)                                     (eq. 10)
//! ```
//!
//! which is eq. 3 with `Jm = 1, Jl = k = r² − 1, b = 2ξ_z(r² − 1)` (eq. 11).
//!
//! # Denormalization of the controller (derived here; 001 step 6 of the algorithm)
//! The loop `P1(s) C(s)` equals the normalized loop `P̂1(ŝ) Ĉ(ŝ)` iff `C(s) = Jm ω_z Ĉ(s/ω_z)`. For
//! `C = K_p + K_i/s + K_d s/(τ s + 1)` this is
//!
//! ```text
//! K_p = Jm ω_z K̂_p (N.m.s/rad),  K_i = Jm ω_z² K̂_i (N.m/rad),  K_d = Jm K̂_d (N.m.s2/rad),  τ = τ̂/ω_z (s)
//! ```
//!
//! the setpoint weights `w_p`, `w_d` are unchanged; frequencies scale as `ω = ω_z ω̂` (so closed-loop
//! poles, `ω*`, `J1` map by `ω_z`), times as `t = t̂/ω_z`, and a disturbance response as
//! `S_l(s) = Ŝ_l(s/ω_z)/(Jm ω_z)`.

use crate::error::DesignError;
use crate::normalize::Gains;
use crate::poly::Poly;
use crate::tf::Tf;
use serde::{Deserialize, Serialize};

/// The two-mass plant, all referred to the motor side, SI units: 000 Fig. 1 (`b = 0`) and 001 eqs. 1–3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwoMass {
    /// Motor inertia `Jm` (kg.m2).
    pub jm: f64,
    /// Load inertia `Jl` (kg.m2).
    pub jl: f64,
    /// Shaft stiffness `Ks` (`k` in 001) (N.m/rad).
    pub ks: f64,
    /// Shaft damping `b` (N.m.s/rad).
    pub b: f64,
}

/// The normalized plant of 001 eq. 10: resonance ratio `r > 1`, antiresonance damping `0 < ξ_z < 1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NormalizedPlant {
    /// Resonance ratio `r = ω_n/ω_z = √(1 + Jl/Jm)` (eq. 5).
    pub r: f64,
    /// Antiresonance damping `ξ_z = b/(2√(k Jl))` (eq. 4).
    pub xi_z: f64,
}

/// The units of a normalization: `ω_z` (rad/s, the time unit is `1/ω_z`) and `Jm` (kg.m2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// Antiresonance `ω_z = √(k/Jl)` (rad/s).
    pub omega_z: f64,
    /// Motor inertia `Jm` (kg.m2).
    pub jm: f64,
}

fn positive(name: &'static str, x: f64) -> Result<f64, DesignError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(DesignError::out_of_range(name, x, "finite and > 0"))
    }
}

impl TwoMass {
    /// Checked: `Jm, Jl, Ks > 0`, `b ≥ 0`, all finite.
    pub fn new(jm: f64, jl: f64, ks: f64, b: f64) -> Result<Self, DesignError> {
        if !(b.is_finite() && b >= 0.0) {
            return Err(DesignError::out_of_range("b", b, "finite and ≥ 0"));
        }
        Ok(TwoMass { jm: positive("Jm", jm)?, jl: positive("Jl", jl)?, ks: positive("Ks", ks)?, b })
    }
    /// The undamped plant of 000 (`b = 0`), checked as [`TwoMass::new`].
    pub fn undamped(jm: f64, jl: f64, ks: f64) -> Result<Self, DesignError> {
        Self::new(jm, jl, ks, 0.0)
    }
    /// Inertia ratio `q = Jm/(Jm+Jl)` (000 eq. 5).
    pub fn q(&self) -> f64 {
        self.jm / (self.jm + self.jl)
    }
    /// Antiresonance `ω_a = √(Ks/Jl)` (rad/s): 000 eq. 3, the `ω_z` of 001 eq. 4.
    pub fn wa(&self) -> f64 {
        (self.ks / self.jl).sqrt()
    }
    /// Undamped resonance `ω_r = √(Ks (1/Jm + 1/Jl))` (rad/s): 000 eq. 2, the `ω_n` of 001 eq. 4;
    /// `ω_r² = ω_a²/q`.
    pub fn wr(&self) -> f64 {
        (self.ks * (1.0 / self.jm + 1.0 / self.jl)).sqrt()
    }
    /// Torque unit of the normalized plant of 000: `T_base = Jm ω_a / q` (N.m per rad/s), so
    /// `u* = T_m / T_base` (000 eq. 4, see [`crate::normalize`]).
    pub fn torque_base(&self) -> f64 {
        self.jm * self.wa() / self.q()
    }
    /// Physical gains of the normalized 000 gains `g` (000 eqs. 7–10) for this plant's `Jm`, `ω_a`, `q`.
    pub fn denormalize(&self, g: &Gains) -> Result<Gains, DesignError> {
        g.denormalize(self.jm, self.wa(), self.q())
    }
    /// `Δ(s) = Jm Jl s² + b(Jm+Jl) s + k(Jm+Jl)`.
    pub fn delta(&self) -> Poly {
        let j = self.jm + self.jl;
        Poly::new(&[self.ks * j, self.b * j, self.jm * self.jl])
    }
    /// Numerator of `P1`: `Jl s² + b s + k`.
    pub fn motor_num(&self) -> Poly {
        Poly::new(&[self.ks, self.b, self.jl])
    }
    /// Numerator of `P2`: `b s + k`.
    pub fn shaft_num(&self) -> Poly {
        Poly::new(&[self.ks, self.b])
    }
    /// Numerator of `P_ll = ω_l/T_l`: `Jm s² + b s + k`.
    pub fn load_num(&self) -> Poly {
        Poly::new(&[self.ks, self.b, self.jm])
    }
    /// `P1 = ω_m/T_m` (eq. 3).
    pub fn p1(&self) -> Tf {
        Tf::new(self.motor_num(), &Poly::s() * &self.delta())
    }
    /// `P2 = ω_l/T_m` (eq. 3), also `ω_m/T_l`.
    pub fn p2(&self) -> Tf {
        Tf::new(self.shaft_num(), &Poly::s() * &self.delta())
    }
    /// `P_ll = ω_l/T_l`: the open-loop load-torque response.
    pub fn p_ll(&self) -> Tf {
        Tf::new(self.load_num(), &Poly::s() * &self.delta())
    }
    /// `ξ_z = b/(2√(Ks Jl))` (001 eq. 4).
    pub fn xi_z(&self) -> f64 {
        self.b / (2.0 * (self.ks * self.jl).sqrt())
    }
    /// `ξ = b √((Jm+Jl)/(4 Ks Jl Jm)) = r ξ_z` (001 eqs. 4–5).
    pub fn xi(&self) -> f64 {
        self.b * ((self.jm + self.jl) / (4.0 * self.ks * self.jl * self.jm)).sqrt()
    }
    /// Resonance ratio `r = √(1 + Jl/Jm)` (eq. 5).
    pub fn r(&self) -> f64 {
        (1.0 + self.jl / self.jm).sqrt()
    }
    /// The normalized plant (eq. 10) and the units (module doc); needs `0 < ξ_z < 1`.
    pub fn normalize(&self) -> Result<(NormalizedPlant, Scaling), DesignError> {
        let n = NormalizedPlant::new(self.r(), self.xi_z())?;
        Ok((n, Scaling { omega_z: self.wa(), jm: self.jm }))
    }
}

impl NormalizedPlant {
    /// Checked: `r > 1`, `0 < ξ_z < 1`, finite.
    pub fn new(r: f64, xi_z: f64) -> Result<Self, DesignError> {
        if !(r.is_finite() && r > 1.0) {
            return Err(DesignError::out_of_range("r", r, "finite and > 1 (r = √(1 + Jl/Jm), 001 eq. 5)"));
        }
        if !(xi_z.is_finite() && xi_z > 0.0 && xi_z < 1.0) {
            return Err(DesignError::out_of_range("xi_z", xi_z, "0 < ξ_z < 1"));
        }
        Ok(NormalizedPlant { r, xi_z })
    }
    /// `N(s) = s² + 2ξ_z s + 1` (antiresonance).
    pub fn n(&self) -> Poly {
        Poly::new(&[1.0, 2.0 * self.xi_z, 1.0])
    }
    /// `d₂(s) = s² + 2ξ_z r² s + r²` (resonance).
    pub fn d2(&self) -> Poly {
        let r2 = self.r * self.r;
        Poly::new(&[r2, 2.0 * self.xi_z * r2, 1.0])
    }
    /// `P̂1(s) = N(s)/(s d₂(s))` (eq. 10).
    pub fn p1(&self) -> Tf {
        Tf::new(self.n(), &Poly::s() * &self.d2())
    }
    /// The equivalent physical plant `Jm = 1, Jl = k = r² − 1, b = 2ξ_z(r² − 1)` (eq. 11).
    pub fn two_mass(&self) -> TwoMass {
        let l = self.r * self.r - 1.0;
        TwoMass { jm: 1.0, jl: l, ks: l, b: 2.0 * self.xi_z * l }
    }
    /// The plant with an inertia `m` at the motor (`Jm = m`, same shaft and load), e.g. `m = 1 + K_d`
    /// for an ideal derivative feedback (001 eq. 26).
    pub fn with_motor_inertia(&self, m: f64) -> Result<TwoMass, DesignError> {
        let p = self.two_mass();
        TwoMass::new(m, p.jl, p.ks, p.b)
    }
}

impl Scaling {
    /// Physical `K_p = Jm ω_z K̂_p`.
    pub fn kp(&self, kp_n: f64) -> f64 {
        self.jm * self.omega_z * kp_n
    }
    /// Physical `K_i = Jm ω_z² K̂_i`.
    pub fn ki(&self, ki_n: f64) -> f64 {
        self.jm * self.omega_z * self.omega_z * ki_n
    }
    /// Physical `K_d = Jm K̂_d`.
    pub fn kd(&self, kd_n: f64) -> f64 {
        self.jm * kd_n
    }
    /// Physical `τ = τ̂/ω_z`.
    pub fn tau(&self, tau_n: f64) -> f64 {
        tau_n / self.omega_z
    }
    /// Physical frequency `ω = ω_z ω̂` (rad/s).
    pub fn omega(&self, w_n: f64) -> f64 {
        self.omega_z * w_n
    }
    /// Physical time `t = t̂/ω_z` (s).
    pub fn time(&self, t_n: f64) -> f64 {
        t_n / self.omega_z
    }
    /// Normalized `K̂_p = K_p/(Jm ω_z)` (inverse of [`Scaling::kp`]).
    pub fn kp_n(&self, kp: f64) -> f64 {
        kp / (self.jm * self.omega_z)
    }
    /// Normalized `K̂_i = K_i/(Jm ω_z²)`.
    pub fn ki_n(&self, ki: f64) -> f64 {
        ki / (self.jm * self.omega_z * self.omega_z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    #[test]
    fn eq3_with_eq11_is_eq10() {
        // 001 eq. 11 inserted in eq. 3 must give eq. 10 (as functions; compare at complex points).
        let n = NormalizedPlant::new(3.0, 0.005).unwrap();
        let (p3, p10) = (n.two_mass().p1(), n.p1());
        for s in [Complex::new(0.1, 0.7), Complex::new(-0.3, 2.9), Complex::new(1.5, -0.2)] {
            assert!((p3.eval(s) - p10.eval(s)).norm() < 1e-13 * p10.eval(s).norm());
        }
        let m = n.two_mass();
        assert!((m.r() - 3.0).abs() < 1e-15 && (m.wa() - 1.0).abs() < 1e-15);
        assert!((m.xi_z() - 0.005).abs() < 1e-17);
        assert!((m.xi() - 3.0 * 0.005).abs() < 1e-16); // eq. 5: r = ξ/ξ_z
                                                       // P2 of eq. 11: (2ξ_z s + 1)/(s d₂) — the numerator of eq. 14.
        let p2 = Tf::new(Poly::new(&[1.0, 0.01]), &Poly::s() * &n.d2());
        assert!((m.p2().eval(Complex::new(0.2, 1.1)) - p2.eval(Complex::new(0.2, 1.1))).norm() < 1e-14);
    }

    #[test]
    fn normalization_round_trip_of_a_physical_plant() {
        let m = TwoMass::new(0.02, 0.1, 50.0, 0.03).unwrap();
        let (n, sc) = m.normalize().unwrap();
        assert!((n.r - 6f64.sqrt()).abs() < 1e-14); // r = √(1 + 0.1/0.02)
        assert!((sc.omega_z - 500f64.sqrt()).abs() < 1e-12);
        assert!((m.wr() / m.wa() - n.r).abs() < 1e-13);
        // P1(s) = P̂1(s/ω_z)/(Jm ω_z)
        for s in [Complex::new(1.0, 20.0), Complex::new(-3.0, 60.0)] {
            let want = n.p1().eval(s / sc.omega_z) / (sc.jm * sc.omega_z);
            assert!((m.p1().eval(s) - want).norm() < 1e-12 * want.norm());
        }
        // Gains: physical PI loop poles are ω_z × normalized loop poles.
        let (kp_n, ki_n) = (4.0, 0.8);
        let a_n = &(&Poly::new(&[0.0, 0.0, 1.0]) * &n.d2()) + &(&n.n() * &Poly::new(&[ki_n, kp_n]));
        let (kp, ki) = (sc.kp(kp_n), sc.ki(ki_n));
        let a = &(&Poly::new(&[0.0, 0.0, 1.0]) * &m.delta()) + &(&m.motor_num() * &Poly::new(&[ki, kp]));
        for z in a_n.roots().unwrap() {
            assert!(a.eval_c(z * sc.omega_z).norm() < 1e-9 * a.coeffs().iter().map(|c| c.abs()).sum::<f64>());
        }
        assert!((sc.kp_n(kp) - kp_n).abs() < 1e-14 && (sc.ki_n(ki) - ki_n).abs() < 1e-14);
        assert!((sc.tau(0.125) * sc.omega_z - 0.125).abs() < 1e-16 && sc.kd(2.0) == 0.04);
        assert!((sc.time(sc.omega_z) - 1.0).abs() < 1e-15 && (sc.omega(1.0) - sc.omega_z).abs() < 1e-15);
    }

    #[test]
    fn bad_parameters_are_errors() {
        for (r, xz) in
            [(1.0, 0.1), (0.5, 0.1), (2.0, 0.0), (2.0, -0.1), (2.0, 1.0), (f64::NAN, 0.1), (2.0, f64::INFINITY)]
        {
            assert!(matches!(NormalizedPlant::new(r, xz), Err(DesignError::OutOfRange { .. })), "{r} {xz}");
        }
        assert!(TwoMass::new(0.0, 1.0, 1.0, 0.1).is_err());
        assert!(TwoMass::new(1.0, 1.0, 1.0, -0.1).is_err());
        assert!(TwoMass::new(1.0, 1.0, f64::NAN, 0.1).is_err());
        // Undamped shaft: ξ_z = 0 is outside the normalized plant's range.
        assert!(TwoMass::new(1.0, 1.0, 1.0, 0.0).unwrap().normalize().is_err());
    }
}
