//! Closed loops of the IP, m-IP and m-IPD speed controllers with the two-mass plant (000 eqs. 11, 13, 14,
//! Fig. 2), and their Routh–Hurwitz stability (000 eq. 12, Table I).
//!
//! # Controller (000 Fig. 2, setpoint on I only)
//!
//! ```text
//! u = F(s) · [ K_i/s · (r − ω_m) − K_p ω_m − K_d s ω_m ] = (K_i r − Q(s) ω_m) / L(s)
//! Q(s) = K_d s² + K_p s + K_i,     L(s) = s (T_d s + 1)
//! ```
//!
//! IP: `K_d = 0`, no filter (`F = 1`, `L = s`); m-IP: `K_d = 0`; m-IPD: all four gains. For m-IP and m-IPD the
//! low-pass `F = 1/(T_d s + 1)` filters the **whole controller output** (I, P and D paths): this is the
//! structure that reproduces the denominators of eqs. 13/14 and the numerator `K_i*(s*²+1)`. Filtering only
//! the P/D path (`u = K_i/s (r − ω_m) − F (K_p + K_d s) ω_m`) gives a different loop (a `K_i T_d` term in
//! `a_3` and `a_1`, and a numerator `K_i(T_d s+1)(s²+1)`); the tests show it does not give eq. 13.
//!
//! # Loop polynomials (normalized plant `P_n = N/D`, `N = s²+1`, `D = s(q s²+1)`, eq. 6)
//!
//! Feedback of `ω_m`: `ω_m D = N u + d`, multiplied by `L`:
//!
//! ```text
//! ω_m (D L + N Q) = K_i N r + L d            ⇒  c(s) = D(s) L(s) + N(s) Q(s)
//! c(s) = q T_d s⁵ + (q + K_d) s⁴ + (T_d + K_p) s³ + (1 + K_i + K_d) s² + K_p s + K_i      (eq. 14)
//! ```
//!
//! which is eq. 13 for `K_d = 0` and eq. 11 for `K_d = T_d = 0`.
//!
//! # Load speed and load-torque disturbance
//!
//! Two-mass equations (speeds, Laplace): `Jm s ω_m = T_m − Ks(ω_m − ω_l)/s`, `Jl s ω_l = Ks(ω_m − ω_l)/s + T_L`,
//! where `T_L` is a torque acting on the load, positive when it accelerates the load (a braking load torque
//! is a negative `T_L`). Eliminating `ω_l`:
//!
//! ```text
//! ω_m = [(Jl s² + Ks) T_m + Ks T_L] / (s (Jm Jl s² + Ks (Jm + Jl)))
//! ω_l = (Ks ω_m + s T_L) / (Jl s² + Ks)
//! ```
//!
//! With `s = ω_a s*`, `u* = T_m/T_base`, `d* = T_L/T_base`, `T_base = Jm ω_a/q` (see [`crate::normalize`]) and
//! `Jm/Jl = q/(1−q)`:
//!
//! ```text
//! ω_m = [N u* + d*] / D,        ω_l = [ω_m + s* d*/(1 − q)] / N
//! ```
//!
//! so the load speed is `ω_m/(s*²+1)` plus a direct disturbance path. Closing the loop (`u* = (K_i r − Q ω_m)/L`):
//!
//! ```text
//! r  → ω_m :  K_i N / c                                  (eqs. 11, 13, 14)
//! r  → ω_l :  K_i / c                                    (all-pole, the G(s) of eq. 17)
//! d* → ω_m :  L / c                                      (zero at s = 0: rejected in steady state)
//! d* → ω_l :  [L/c + s/(1−q)] / N = s [L (q s² + 1 − q)/s + Q] / ((1 − q) c)
//! ```
//!
//! The last form uses `c + (1−q)(T_d s+1) = (s²+1)[(T_d s+1)(q s² + 1 − q) + Q]` (both sides vanish at `s = ±j`,
//! checked in the tests), so the `j`-axis pair cancels.

use crate::error::DesignError;
use crate::normalize::{check_q, Gain, Gains};
use crate::poly::{Poly, RouthViolation};
use crate::ratios::characteristic_ratios;
use crate::tf::Tf;
pub use crate::types::Controller;
use serde::{Deserialize, Serialize};

impl Controller {
    /// `(Q, L)` of the control law `u = (K_i r − Q ω)/L`: `Q = K_d s² + K_p s + K_i`, `L = s (T_d s + 1)`
    /// (`L = s` for IP). Gains the controller lacks are ignored.
    pub fn law(self, g: &Gains) -> (Poly, Poly) {
        let g = self.restrict(g);
        let l = if self == Controller::Ip { Poly::s() } else { Poly::new(&[0.0, 1.0, g.td]) };
        (Poly::new(&[g.ki, g.kp, g.kd]), l)
    }
}

/// Characteristic polynomial `D L + N Q` of a loop with any plant `N/D` (normalized or physical, eq. 1) and
/// the control law of `controller` (gains in the plant's units; unused gains ignored). Pure algebra.
pub fn loop_characteristic(plant: &Tf, controller: Controller, g: &Gains) -> Poly {
    let (q_, l) = controller.law(g);
    &(&plant.den * &l) + &(&plant.num * &q_)
}

/// Characteristic polynomial with the normalized plant (eq. 11 / 13 / 14), multiplied out from the plant and
/// controller polynomials. Pure algebra: defined for any real `q` and gains (no validation, no panic).
pub fn characteristic(controller: Controller, q: f64, g: &Gains) -> Poly {
    let plant = Tf::new(Poly::new(&[1.0, 0.0, 1.0]), Poly::new(&[0.0, 1.0, 0.0, q]));
    loop_characteristic(&plant, controller, g)
}

/// `P_n` of eq. 6 without the range check on `q`.
fn plant(q: f64) -> Tf {
    Tf::new(Poly::new(&[1.0, 0.0, 1.0]), Poly::new(&[0.0, 1.0, 0.0, q]))
}

/// A validated normalized closed loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoop {
    /// The controller kind.
    pub controller: Controller,
    /// Inertia ratio `q = Jm/(Jm+Jl)` (eq. 5), in `(0, 1)`.
    pub q: f64,
    /// Normalized gains (absent ones are 0).
    pub gains: Gains,
}

impl ClosedLoop {
    /// `q ∈ (0, 1)`, finite gains, gains the controller lacks must be 0, `T_d* > 0` for m-IP / m-IPD.
    pub fn new(controller: Controller, q: f64, gains: Gains) -> Result<Self, DesignError> {
        check_q(q)?;
        gains.check_finite()?;
        for g in Gain::ALL {
            if !controller.has(g) && gains.get(g) != 0.0 {
                return Err(DesignError::GainNotInController { controller, gain: g, value: gains.get(g) });
            }
        }
        if controller.has(Gain::Td) && !(gains.td > 0.0) {
            return Err(DesignError::NonPositive { name: "T_d*", value: gains.td });
        }
        Ok(ClosedLoop { controller, q, gains })
    }
    /// `c(s*)` (eq. 11 / 13 / 14).
    pub fn characteristic(&self) -> Poly {
        characteristic(self.controller, self.q, &self.gains)
    }
    /// Characteristic ratios `γ_1..γ_{n−1}` of `c` (eq. 16; closed forms eqs. 18–20, 24–27, 43–46).
    pub fn ratios(&self) -> Result<Vec<f64>, DesignError> {
        characteristic_ratios(&self.characteristic())
    }
    /// Routh–Hurwitz test of `c`, naming the first violated condition.
    pub fn stability(&self) -> Result<(), RouthViolation> {
        self.characteristic().routh()
    }
    /// Reference → motor speed: `K_i (s*²+1) / c` (eqs. 11, 13, 14).
    pub fn reference_to_motor(&self) -> Tf {
        Tf::new(Poly::new(&[self.gains.ki, 0.0, self.gains.ki]), self.characteristic())
    }
    /// Reference → load speed: `K_i / c` (all-pole).
    pub fn reference_to_load(&self) -> Tf {
        Tf::new(Poly::constant(self.gains.ki), self.characteristic())
    }
    /// Normalized load torque `d* = T_L q/(Jm ω_a)` → motor speed: `L / c`.
    pub fn disturbance_to_motor(&self) -> Tf {
        Tf::new(self.controller.law(&self.gains).1, self.characteristic())
    }
    /// Normalized load torque `d*` → load speed: `s [(T_d s+1)(q s²+1−q) + Q] / ((1−q) c)`.
    pub fn disturbance_to_load(&self) -> Tf {
        let (q_, l) = self.controller.law(&self.gains);
        let lf = Poly::new(&[l.coeff(1), l.coeff(2)]); // L/s = T_d s + 1
        let inner = &(&lf * &Poly::new(&[1.0 - self.q, 0.0, self.q])) + &q_;
        Tf::new(&Poly::s() * &inner, self.characteristic().scale(1.0 - self.q))
    }
    /// The normalized plant of this loop (eq. 6).
    pub fn plant(&self) -> Tf {
        plant(self.q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normalize::normalized_plant;
    use crate::twomass::TwoMass;
    use nalgebra::Complex;

    fn gains(kp: f64, ki: f64, kd: f64, td: f64) -> Gains {
        Gains { kp, ki, kd, td }
    }

    fn assert_poly_eq(a: &Poly, b: &Poly, tol: f64, what: &str) {
        let n = a.degree().max(b.degree());
        for i in 0..=n {
            assert!((a.coeff(i) - b.coeff(i)).abs() <= tol, "{what}: a_{i} {} vs {}", a.coeff(i), b.coeff(i));
        }
    }

    #[test]
    fn derived_polynomials_equal_printed_eqs_11_13_14() {
        let (q, kp, ki, kd, td) = (0.37, 0.83, 0.21, -0.45, 0.13);
        // eq. 11: q s⁴ + K_p s³ + (1 + K_i) s² + K_p s + K_i
        let eq11 = Poly::from_descending(&[q, kp, 1.0 + ki, kp, ki]);
        assert_poly_eq(&characteristic(Controller::Ip, q, &gains(kp, ki, 0.0, 0.0)), &eq11, 1e-15, "eq. 11");
        // eq. 13: T_d q s⁵ + q s⁴ + (T_d + K_p) s³ + (1 + K_i) s² + K_p s + K_i
        let eq13 = Poly::from_descending(&[td * q, q, td + kp, 1.0 + ki, kp, ki]);
        assert_poly_eq(&characteristic(Controller::Mip, q, &gains(kp, ki, 0.0, td)), &eq13, 1e-15, "eq. 13");
        // eq. 14 (printed "K_n" read as K_p): q T_d s⁵ + (q + K_d) s⁴ + (T_d + K_p) s³ + (1 + K_i + K_d) s² + K_p s + K_i
        let eq14 = Poly::from_descending(&[q * td, q + kd, td + kp, 1.0 + ki + kd, kp, ki]);
        assert_poly_eq(&characteristic(Controller::Mipd, q, &gains(kp, ki, kd, td)), &eq14, 1e-15, "eq. 14");
        // Numerators K_i*(s*²+1) of eqs. 11/13/14.
        let cl = ClosedLoop::new(Controller::Mipd, q, gains(kp, ki, kd, td)).unwrap();
        assert_eq!(cl.reference_to_motor().num, Poly::new(&[ki, 0.0, ki]));
    }

    #[test]
    fn filter_on_the_p_path_only_does_not_give_eq_13() {
        // Alternative m-IP: u = K_i/s (r − ω) − K_p/(T_d s+1) ω. Over the common denominator s(T_d s + 1):
        // u = [K_i (T_d s+1) r − (K_i (T_d s+1) + K_p s) ω] / (s (T_d s+1)).
        let (q, kp, ki, td) = (0.5, 0.75, 0.19, 0.19);
        let p = normalized_plant(q).unwrap();
        let l = Poly::new(&[0.0, 1.0, td]);
        let q_alt = Poly::new(&[ki, kp + ki * td]);
        let c_alt = &(&p.den * &l) + &(&p.num * &q_alt);
        let num_alt = &p.num * &Poly::new(&[ki, ki * td]);
        let eq13 = Poly::from_descending(&[td * q, q, td + kp, 1.0 + ki, kp, ki]);
        // Differs from eq. 13 by K_i T_d in a_3 and a_1, and the numerator is not K_i (s²+1).
        assert!((c_alt.coeff(3) - eq13.coeff(3) - ki * td).abs() < 1e-15);
        assert!((c_alt.coeff(1) - eq13.coeff(1) - ki * td).abs() < 1e-15);
        assert!((c_alt.coeff(3) - eq13.coeff(3)).abs() > 1e-3);
        assert_eq!(num_alt.degree(), 3);
        // The whole-output filter reproduces eq. 13 exactly.
        let whole = ClosedLoop::new(Controller::Mip, q, gains(kp, ki, 0.0, td)).unwrap();
        assert_poly_eq(&whole.characteristic(), &eq13, 1e-15, "eq. 13");
    }

    /// Closed loop assembled directly from the block diagram, evaluated pointwise: the plant equations
    /// `ω_m D = N u + d`, `ω_l N = ω_m + s d/(1−q)`, controller `u = F (K_i (r−ω_m)/s − (K_p + K_d s) ω_m)`.
    fn pointwise(cl: &ClosedLoop, s: Complex<f64>, r: f64, d: f64) -> (Complex<f64>, Complex<f64>) {
        let (q, g) = (cl.q, cl.gains);
        let f = if cl.controller == Controller::Ip { Complex::new(1.0, 0.0) } else { 1.0 / (s * g.td + 1.0) };
        let n = s * s + 1.0;
        let dd = s * (s * s * q + 1.0);
        // ω_m (D + N F (K_i/s + K_p + K_d s)) = N F K_i/s r + d
        let cfb = f * (g.ki / s + g.kp + s * g.kd);
        let wm = (n * f * (g.ki / s) * r + d) / (dd + n * cfb);
        let wl = (wm + s * d / (1.0 - q)) / n;
        (wm, wl)
    }

    #[test]
    fn load_speed_and_disturbance_transfer_functions_match_the_block_diagram() {
        for (c, g) in [
            (Controller::Ip, gains(0.88, 0.25, 0.0, 0.0)),
            (Controller::Mip, gains(0.75, 0.19, 0.0, 0.19)),
            (Controller::Mipd, gains(0.31, 0.07, -0.55, 0.03)),
        ] {
            let cl = ClosedLoop::new(c, 0.7, g).unwrap();
            for w in [0.2, 0.9, 1.7, 4.0] {
                let s = Complex::new(0.1, w);
                let (wm_r, wl_r) = pointwise(&cl, s, 1.0, 0.0);
                let (wm_d, wl_d) = pointwise(&cl, s, 0.0, 1.0);
                for (tf, want, what) in [
                    (cl.reference_to_motor(), wm_r, "r→ω_m"),
                    (cl.reference_to_load(), wl_r, "r→ω_l"),
                    (cl.disturbance_to_motor(), wm_d, "d→ω_m"),
                    (cl.disturbance_to_load(), wl_d, "d→ω_l"),
                ] {
                    let got = tf.eval(s);
                    assert!((got - want).norm() < 1e-11 * want.norm().max(1.0), "{c} {what} at {s}: {got} vs {want}");
                }
            }
            // Disturbance at the load is rejected in steady state; unit reference gives unit speeds.
            assert_eq!(cl.disturbance_to_motor().dc_gain(), 0.0);
            assert_eq!(cl.disturbance_to_load().dc_gain(), 0.0);
            assert!((cl.reference_to_load().dc_gain() - 1.0).abs() < 1e-15);
            // c + (1−q)(T_d s + 1) vanishes at s = j (the factorization used for d → ω_l).
            let lf = if c == Controller::Ip { Poly::constant(1.0) } else { Poly::new(&[1.0, g.td]) };
            let v = &cl.characteristic() + &lf.scale(1.0 - cl.q);
            assert!(v.eval_c(Complex::new(0.0, 1.0)).norm() < 1e-14);
        }
    }

    /// RK4 simulation of the *physical* loop of Fig. 2 (eq. 1 plant as a two-mass ODE, gains by eqs. 7–10):
    /// state `[ω_m, ω_l, θ (twist), x (∫(r − ω_m)), T (filtered torque)]`, speed reference `r` and load torque
    /// `T_L` steps at `t = 0`; samples every `h·sub`. `Jm ω̇_m = T − Ks θ`, `Jl ω̇_l = Ks θ + T_L`, `θ̇ = ω_m − ω_l`,
    /// `u = K_i x − K_p ω_m − K_d ω̇_m`, and `T_d Ṫ = u − T` (IP: `T = u`).
    fn simulate(
        p: &TwoMass,
        c: Controller,
        g: &Gains,
        (r, tl): (f64, f64),
        (h, sub, n): (f64, usize, usize),
    ) -> Vec<[f64; 5]> {
        let f = |x: &[f64; 5]| -> [f64; 5] {
            let ip = |t: f64| (t - p.ks * x[2]) / p.jm; // ω̇_m for motor torque t
            let (t, dwm) = if c == Controller::Ip {
                let t = g.ki * x[3] - g.kp * x[0];
                (t, ip(t))
            } else {
                (x[4], ip(x[4]))
            };
            let u = g.ki * x[3] - g.kp * x[0] - g.kd * dwm;
            let dt = if c == Controller::Ip { 0.0 } else { (u - t) / g.td };
            [dwm, (p.ks * x[2] + tl) / p.jl, x[0] - x[1], r - x[0], dt]
        };
        let mut x = [0.0; 5];
        let mut out = vec![x];
        for _ in 0..n {
            for _ in 0..sub {
                let k1 = f(&x);
                let k2 = f(&std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]));
                let k3 = f(&std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]));
                let k4 = f(&std::array::from_fn(|i| x[i] + h * k3[i]));
                x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
            }
            out.push(x);
        }
        out
    }

    #[test]
    fn simulated_physical_loops_match_the_normalized_step_responses() {
        // Each CRA design (IP, m-IP at q = 0.5; m-IPD at q = 0.7 with its negative K_d*) denormalized onto a
        // physical plant, simulated by RK4 in seconds, must equal the exact steps of r → ω_m, r → ω_l and
        // T_L → ω_l at t* = ω_a t (with d* = T_L/T_base, T_base = Jm ω_a/q).
        use crate::cra::{design_ip, design_mip, design_mipd};
        for (c, jm, jl) in [(Controller::Ip, 0.5, 0.5), (Controller::Mip, 0.5, 0.5), (Controller::Mipd, 0.7, 0.3)] {
            let p = TwoMass::undamped(jm, jl, 1.2).unwrap();
            let d = c.design(p.q()).unwrap();
            let by_name = match c {
                Controller::Ip => design_ip(p.q()),
                Controller::Mip => design_mip(p.q()),
                Controller::Mipd => design_mipd(p.q()),
            };
            assert_eq!(Ok(&d), by_name.as_ref(), "{c}");
            let cl = d.closed_loop();
            let phys = p.denormalize(&d.gains).unwrap();
            let (r, tl) = (3.0, -0.4);
            let (dt_n, n, sub) = (0.05, 600, 25); // t* up to 30
            let h = dt_n / p.wa() / sub as f64;
            let sim = simulate(&p, c, &phys, (r, tl), (h, sub, n));
            let (_, ym) = cl.reference_to_motor().step(dt_n * n as f64, dt_n).unwrap();
            let (_, yl) = cl.reference_to_load().step(dt_n * n as f64, dt_n).unwrap();
            let (_, yd) = cl.disturbance_to_load().step(dt_n * n as f64, dt_n).unwrap();
            let (_, ydm) = cl.disturbance_to_motor().step(dt_n * n as f64, dt_n).unwrap();
            let dn = tl / p.torque_base();
            let mut worst = 0.0f64;
            for k in 0..=n {
                let (wm, wl) = (r * ym[k] + dn * ydm[k], r * yl[k] + dn * yd[k]);
                worst = worst.max((sim[k][0] - wm).abs()).max((sim[k][1] - wl).abs());
            }
            assert!(worst < 1e-6 * r, "{c}: worst deviation {worst}");
            // Steady state: both speeds at the reference despite the load torque (integral action).
            assert!((sim[n][0] - r).abs() < 0.02 * r && (sim[n][1] - r).abs() < 0.02 * r, "{c}: {:?}", sim[n]);
        }
    }

    #[test]
    fn ip_stable_for_all_q_in_0_1_with_positive_gains_eq_12_table_i() {
        for &q in &[0.01, 0.2, 0.5, 0.8, 0.99] {
            for &kp in &[0.05, 0.5, 2.0, 10.0] {
                for &ki in &[0.01, 0.25, 1.0, 5.0] {
                    let cl = ClosedLoop::new(Controller::Ip, q, gains(kp, ki, 0.0, 0.0)).unwrap();
                    assert_eq!(cl.stability(), Ok(()), "q={q} kp={kp} ki={ki}");
                }
            }
        }
        // Table I row s¹: K_p(1−q)/((1+K_i)−q) < 0 for 1 < q < 1 + K_i: unstable (q ≥ 1 is not a two-mass system).
        let c = characteristic(Controller::Ip, 1.1, &gains(0.5, 0.25, 0.0, 0.0));
        assert!(matches!(c.routh(), Err(RouthViolation::FirstColumn { power: 1, .. })), "{:?}", c.routh());
        assert!(c.roots().unwrap().iter().any(|z| z.re > 0.0));
    }

    #[test]
    fn mip_stable_iff_kp_minus_td_ki_positive() {
        // 000 Sect. II: with K_p, K_i, T_d > 0 and q < 1, stable ⇔ K_p − T_d K_i > 0.
        for &q in &[0.1, 0.5, 0.9] {
            for &kp in &[0.1, 0.6, 2.0] {
                for &ki in &[0.05, 0.5, 3.0] {
                    for &td in &[0.01, 0.3, 1.0, 5.0] {
                        let cl = ClosedLoop::new(Controller::Mip, q, gains(kp, ki, 0.0, td)).unwrap();
                        let m = kp - td * ki;
                        if m.abs() < 1e-9 {
                            continue;
                        }
                        assert_eq!(cl.stability().is_ok(), m > 0.0, "q={q} kp={kp} ki={ki} td={td}");
                    }
                }
            }
        }
        // Routh table of eq. 13 by hand (m = K_p − T_d K_i):
        //   s⁵: q T_d, T_d + K_p, K_p      s⁴: q, 1 + K_i, K_i      s³: m, m
        //   s²: 1 + K_i − q, K_i           s¹: m (1 − q)/(1 + K_i − q)   s⁰: K_i
        // so for m < 0 (and 0 < q < 1, K_i, T_d > 0) the first column has signs + + − + − +: the s³ entry is
        // exactly m and there are 4 sign changes, i.e. four right-half-plane roots.
        let (q, kp, ki, td) = (0.5, 0.4, 2.0, 0.5);
        let c = characteristic(Controller::Mip, q, &gains(kp, ki, 0.0, td));
        let m = kp - td * ki;
        match c.routh() {
            Err(RouthViolation::FirstColumn { power: 3, value, sign_changes: 4 }) => {
                assert!((value - m).abs() < 1e-14, "{value}")
            }
            other => panic!("{other:?}"),
        }
        let first: Vec<f64> = crate::poly::routh_table(&c).iter().map(|r| r[0]).collect();
        let hand = [q * td, q, m, 1.0 + ki - q, m * (1.0 - q) / (1.0 + ki - q), ki];
        assert!(first.iter().zip(hand).all(|(a, b)| (a - b).abs() < 1e-14), "{first:?} vs {hand:?}");
        assert_eq!(c.roots().unwrap().iter().filter(|z| z.re > 0.0).count(), 4);
    }

    #[test]
    fn routh_agrees_with_root_locations_on_a_grid() {
        let mut stable = 0;
        let mut unstable = 0;
        for &q in &[0.05, 0.3, 0.6, 0.95] {
            for &kp in &[-0.2, 0.15, 0.9, 3.0] {
                for &ki in &[-0.1, 0.05, 0.4, 2.0] {
                    for &kd in &[-0.8, -0.2, 0.0, 0.5] {
                        for &td in &[0.02, 0.3, 2.0] {
                            for c in [Controller::Ip, Controller::Mip, Controller::Mipd] {
                                let p = characteristic(c, q, &gains(kp, ki, kd, td));
                                let rhp = p.roots().unwrap().iter().filter(|z| z.re >= -1e-9).count();
                                let r = p.routh();
                                assert_eq!(r.is_ok(), rhp == 0, "{c} q={q} kp={kp} ki={ki} kd={kd} td={td}: {r:?}");
                                if r.is_ok() {
                                    stable += 1;
                                } else {
                                    unstable += 1;
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(stable > 100 && unstable > 100, "{stable} stable, {unstable} unstable");
    }

    #[test]
    fn bad_loops_are_errors() {
        let g = gains(0.5, 0.2, 0.1, 0.0);
        assert_eq!(
            ClosedLoop::new(Controller::Ip, 0.5, g),
            Err(DesignError::GainNotInController { controller: Controller::Ip, gain: Gain::Kd, value: 0.1 })
        );
        assert_eq!(
            ClosedLoop::new(Controller::Mipd, 0.5, g),
            Err(DesignError::NonPositive { name: "T_d*", value: 0.0 })
        );
        assert_eq!(ClosedLoop::new(Controller::Mip, -0.5, g), Err(DesignError::QOutOfRange { q: -0.5 }));
        assert!(matches!(
            ClosedLoop::new(Controller::Ip, 0.5, gains(f64::NAN, 0.1, 0.0, 0.0)),
            Err(DesignError::NonFinite { name: "K_p*", .. })
        ));
        let e = ClosedLoop::new(Controller::Ip, 0.5, g).unwrap_err().to_string();
        assert!(e.contains("K_d*") && e.contains("K_p*, K_i*"), "{e}");
    }
}
