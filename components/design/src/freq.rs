//! Frequency-domain tools for [`Tf`]: frequency response on a grid, the H∞ norm and the −3 dB
//! bandwidth, computed **exactly** from polynomial roots, with grid versions as cross-checks.
//!
//! # |G(iω)|² as a rational function of x = ω²
//! For a real polynomial `p`, `p(s)p(−s)` is even, and `|p(iω)|² = p(iω)p(−iω) = Σ_k e_{2k} (−1)^k x^k`
//! with `e` the coefficients of `p(s)p(−s)`. So `|G(iω)|² = N(x)/D(x)` with `N = |num|²`, `D = |den|²`.
//!
//! # H∞ norm (stable, proper G)
//! `‖G‖∞ = sup_ω |G(iω)|` is attained at `ω = 0`, at `ω → ∞` (`|b_n/a_n|` when `deg num = deg den`,
//! else 0), or at a stationary point of `N/D`: a positive real root of `N'D − ND'`. All positive real
//! roots are found by Sturm isolation ([`crate::sturm`]) and, as a second net, the near-real roots
//! of [`crate::roots`] (Aberth); `|G|` is evaluated directly at every candidate and the largest is the
//! norm. This is exact up to rounding even for very lightly damped peaks (ξ = 0.005), where a grid
//! would need refinement. [`Tf::peak_grid`] (log grid + golden-section refinement of every local
//! maximum) is the independent cross-check.
//!
//! # −3 dB bandwidth
//! The first `ω > 0` where `|G(iω)|` drops below `|G(0)|/√2`: the first positive root `x` of
//! `N(x) − (|G(0)|²/2) D(x)` at which that polynomial changes sign (a tangency is skipped); `ω = √x`.
//! [`Tf::bandwidth_grid`] (grid scan + bisection) is the cross-check.

use crate::error::DesignError;
use crate::poly::Poly;
use crate::sturm::{positive_roots, root_bound};
use crate::tf::Tf;
use nalgebra::Complex;
use serde::{Deserialize, Serialize};
use torsion_core::Num;

/// A peak of `|G(iω)|`: its value and where (`omega = ∞` for the high-frequency limit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// The peak value `|G(iω)|`.
    pub gain: f64,
    /// The `ω` where it is attained (`∞` for the high-frequency limit).
    pub omega: f64,
}

/// `n ≥ 2` points from `10^a` to `10^b`, equally spaced in `log ω`.
pub fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    let n = n.max(2);
    (0..n).map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64)).collect()
}

/// `|p(iω)|²` as a polynomial in `x = ω²` (module doc).
pub fn mag2_poly(p: &Poly) -> Poly {
    let neg =
        Poly::new(&p.coeffs().iter().enumerate().map(|(i, &c)| if i % 2 == 1 { -c } else { c }).collect::<Vec<_>>());
    let e = p * &neg;
    Poly::new(
        &(0..=e.degree() / 2).map(|k| if k % 2 == 1 { -e.coeff(2 * k) } else { e.coeff(2 * k) }).collect::<Vec<_>>(),
    )
}

/// Positive real roots of `p`: Sturm isolation, plus the real parts of near-real Aberth roots.
fn positive_candidates(p: &Poly) -> Result<Vec<f64>, DesignError> {
    if p.is_zero() {
        return Ok(Vec::new());
    }
    let mut v = positive_roots(p)?;
    for z in p.roots()? {
        if z.re > 0.0 && z.im.abs() <= 1e-6 * z.norm() {
            v.push(z.re);
        }
    }
    Ok(v)
}

impl Tf {
    /// `G(iω)` on a grid.
    pub fn freq_response(&self, w: &[f64]) -> Vec<Complex<f64>> {
        w.iter().map(|&w| self.freq(w)).collect()
    }
    /// `(N, D)` with `|G(iω)|² = N(ω²)/D(ω²)`.
    pub fn mag2(&self) -> (Poly, Poly) {
        (mag2_poly(&self.num), mag2_poly(&self.den))
    }
    /// `lim_{ω→∞} |G(iω)|` of a proper `G`.
    fn gain_at_infinity(&self) -> f64 {
        if self.num.is_zero() || self.num.degree() < self.den.degree() {
            0.0
        } else {
            (self.num.leading() / self.den.leading()).abs()
        }
    }
    /// Exact H∞ norm of a stable proper `G` (module doc).
    pub fn hinf_norm(&self) -> Result<Peak, DesignError> {
        self.check_stable()?;
        let mut best = Peak { gain: self.freq(0.0).norm(), omega: 0.0 };
        let inf = self.gain_at_infinity();
        if inf > best.gain {
            best = Peak { gain: inf, omega: f64::INFINITY };
        }
        let (n, d) = self.mag2();
        let stat = &(&n.derivative() * &d) - &(&n * &d.derivative());
        for x in positive_candidates(&stat)? {
            let g = self.freq(x.sqrt()).norm();
            if g > best.gain {
                best = Peak { gain: g, omega: x.sqrt() };
            }
        }
        Ok(best)
    }
    /// Grid estimate of `sup |G(iω)|` over `[w_lo, w_hi]`: `n` log-spaced points, then golden-section
    /// refinement (in `log ω`) of every local maximum. Cross-check of [`Tf::hinf_norm`].
    pub fn peak_grid(&self, w_lo: f64, w_hi: f64, n: usize) -> Result<Peak, DesignError> {
        self.check_proper()?;
        check_band(w_lo, w_hi)?;
        let w = logspace(w_lo.log10(), w_hi.log10(), n);
        let m: Vec<f64> = w.iter().map(|&w| self.freq(w).norm()).collect();
        let mut best = Peak { gain: m[0], omega: w[0] };
        for i in 0..w.len() {
            let left = i == 0 || m[i] >= m[i - 1];
            let right = i + 1 == w.len() || m[i] >= m[i + 1];
            if !(left && right) {
                continue;
            }
            let (a, b) = (w[i.saturating_sub(1)].ln(), w[(i + 1).min(w.len() - 1)].ln());
            let p = golden_max(|u| self.freq(u.exp()).norm(), a, b);
            for cand in [Peak { gain: m[i], omega: w[i] }, p] {
                if cand.gain > best.gain {
                    best = cand;
                }
            }
        }
        Ok(best)
    }
    /// Exact −3 dB bandwidth (module doc); `None` when `|G|` never drops below `|G(0)|/√2`.
    /// Requires a proper `G` with `G(0)` finite and nonzero.
    pub fn bandwidth_3db(&self) -> Result<Option<f64>, DesignError> {
        let g0 = self.dc_reference()?;
        let (n, d) = self.mag2();
        let f = &n - &d.scale(0.5 * g0 * g0);
        if f.is_zero() {
            return Ok(None);
        }
        let roots = positive_candidates(&f)?;
        let mut roots: Vec<f64> = roots.into_iter().filter(|x| x.is_finite()).collect();
        roots.sort_by(f64::total_cmp);
        roots.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
        let top = 2.0 * root_bound(&f) + 1.0;
        for (i, &x) in roots.iter().enumerate() {
            let next = roots.get(i + 1).copied().unwrap_or(top.max(2.0 * x + 1.0));
            if f.eval(0.5 * (x + next)) < 0.0 {
                return Ok(Some(x.sqrt()));
            }
        }
        Ok(None)
    }
    /// Grid estimate of the −3 dB bandwidth on `[w_lo, w_hi]` (first crossing, refined by bisection).
    pub fn bandwidth_grid(&self, w_lo: f64, w_hi: f64, n: usize) -> Result<Option<f64>, DesignError> {
        let g0 = self.dc_reference()?;
        check_band(w_lo, w_hi)?;
        let level = g0 / std::f64::consts::SQRT_2;
        let w = logspace(w_lo.log10(), w_hi.log10(), n);
        let Some(k) = w.iter().position(|&w| self.freq(w).norm() < level) else { return Ok(None) };
        let (mut a, mut b) = (if k == 0 { 0.0 } else { w[k - 1] }, w[k]);
        while b - a > 1e-14 * b {
            let m = 0.5 * (a + b);
            if self.freq(m).norm() < level {
                b = m;
            } else {
                a = m;
            }
        }
        Ok(Some(0.5 * (a + b)))
    }
    /// `|G(0)|`, checked finite and nonzero, for a proper `G`.
    fn dc_reference(&self) -> Result<f64, DesignError> {
        self.check_proper()?;
        let g0 = self.dc_gain().abs();
        if !(g0.is_finite() && g0 > 0.0) {
            return Err(DesignError::Invalid {
                what: "transfer function for a bandwidth",
                why: format!("|G(0)| = {} (allowed: finite and > 0)", Num(g0)),
            });
        }
        Ok(g0)
    }
}

fn check_band(w_lo: f64, w_hi: f64) -> Result<(), DesignError> {
    if !(w_lo.is_finite() && w_lo > 0.0) {
        return Err(DesignError::out_of_range("w_lo", w_lo, "finite and > 0"));
    }
    if !(w_hi.is_finite() && w_hi > w_lo) {
        return Err(DesignError::out_of_range("w_hi", w_hi, "finite and > w_lo"));
    }
    Ok(())
}

/// Golden-section maximization of `f(u)` on `[a, b]`, 80 iterations; returns `(f, e^u)` as a [`Peak`].
fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> Peak {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..80 {
        if fc > fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let u = 0.5 * (a + b);
    Peak { gain: f(u), omega: u.exp() }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn second_order(xi: f64) -> Tf {
        Tf::new(Poly::constant(1.0), Poly::new(&[1.0, 2.0 * xi, 1.0]))
    }

    #[test]
    fn mag2_is_the_squared_modulus() {
        let p = Poly::new(&[0.7, -1.3, 2.0, 0.4, -0.9]);
        let m = mag2_poly(&p);
        for w in [0.0, 0.3, 1.0, 2.7] {
            let z = p.eval_c(Complex::new(0.0, w));
            assert!((m.eval(w * w) - z.norm_sqr()).abs() < 1e-12 * (1.0 + z.norm_sqr()));
        }
    }

    #[test]
    fn hinf_of_lightly_damped_second_order_is_analytic() {
        // 1/(s² + 2ξs + 1): peak 1/(2ξ√(1−ξ²)) at ω = √(1 − 2ξ²).
        for xi in [0.005, 0.05, 0.3] {
            let p = second_order(xi).hinf_norm().unwrap();
            let want = 1.0 / (2.0 * xi * (1.0 - xi * xi).sqrt());
            assert!((p.gain - want).abs() < 1e-9, "ξ = {xi}: {} vs {want}", p.gain);
            assert!((p.omega - (1.0 - 2.0 * xi * xi).sqrt()).abs() < 1e-9);
            let grid = second_order(xi).peak_grid(1e-2, 1e2, 2000).unwrap();
            assert!((grid.gain - want).abs() < 1e-7 * want, "grid {} vs {want}", grid.gain);
        }
        // No resonance for ξ ≥ 1/√2: the norm is G(0) = 1.
        assert_eq!(second_order(0.8).hinf_norm().unwrap(), Peak { gain: 1.0, omega: 0.0 });
    }

    #[test]
    fn hinf_of_two_peaks_and_of_biproper() {
        // Two lightly damped modes; the grid with refinement must agree with the exact norm.
        let g = Tf::new(Poly::new(&[1.0, 0.1]), &Poly::new(&[1.0, 0.01, 1.0]) * &Poly::new(&[9.0, 0.006, 1.0]));
        let (e, gr) = (g.hinf_norm().unwrap(), g.peak_grid(1e-2, 1e2, 3000).unwrap());
        assert!((e.gain - gr.gain).abs() < 1e-6 * e.gain, "{e:?} vs {gr:?}");
        // (2s + 1)/(s + 1): sup at ω → ∞ equals 2.
        let h = Tf::new(Poly::new(&[1.0, 2.0]), Poly::new(&[1.0, 1.0])).hinf_norm().unwrap();
        assert_eq!(h, Peak { gain: 2.0, omega: f64::INFINITY });
    }

    #[test]
    fn bandwidth_of_first_order_lag_is_its_pole() {
        for a in [0.1, 1.0, 37.0] {
            let g = Tf::new(Poly::constant(3.0 * a), Poly::new(&[a, 1.0]));
            let bw = g.bandwidth_3db().unwrap().unwrap();
            assert!((bw - a).abs() < 1e-12 * a, "{bw} vs {a}");
            let grid = g.bandwidth_grid(1e-3, 1e3, 500).unwrap().unwrap();
            assert!((grid - a).abs() < 1e-10 * a);
        }
        // Second order ξ = 1/√2 (Butterworth): bandwidth ω_n.
        let bw = second_order(std::f64::consts::FRAC_1_SQRT_2).bandwidth_3db().unwrap().unwrap();
        assert!((bw - 1.0).abs() < 1e-12);
        // Resonant case: the first crossing is above ω_n; compare to grid.
        let g = second_order(0.1);
        let (e, gr) = (g.bandwidth_3db().unwrap().unwrap(), g.bandwidth_grid(1e-2, 1e2, 400).unwrap().unwrap());
        assert!((e - gr).abs() < 1e-10, "{e} vs {gr}");
        // All-pass never drops: no bandwidth.
        let ap = Tf::new(Poly::new(&[1.0, -1.0]), Poly::new(&[1.0, 1.0]));
        assert_eq!(ap.bandwidth_3db().unwrap(), None);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let unstable = Tf::new(Poly::constant(1.0), Poly::new(&[1.0, -0.1, 1.0]));
        assert!(matches!(unstable.hinf_norm(), Err(DesignError::Unstable { .. })));
        let integrator = Tf::new(Poly::constant(1.0), Poly::s());
        assert!(integrator.hinf_norm().is_err());
        assert!(integrator.bandwidth_3db().is_err());
        let improper = Tf::new(Poly::new(&[0.0, 0.0, 1.0]), Poly::new(&[1.0, 1.0]));
        assert!(matches!(improper.hinf_norm(), Err(DesignError::Improper { .. })));
        assert!(second_order(0.1).peak_grid(0.0, 1.0, 10).is_err());
        assert!(second_order(0.1).bandwidth_grid(1.0, 0.5, 10).is_err());
    }
}
