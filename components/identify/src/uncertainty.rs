//! The multiplicative uncertainty of the identified nominal plant (001 eqs. 23–24).
//!
//! 001 writes the true plant as `P = P_n (1 + δ)` (eq. 23) and bounds the admissible `ω*` by
//! `‖T δ‖∞ < 1` (eq. 24) with an upper bound of `|δ(iω)|` "obtained from an automatic
//! identification experiment". The nominal plant here is the continuous `P1(iω)` of the fitted
//! parameters (001 eq. 8, [`crate::fit::Params::continuous`]), the plant the design math uses; so
//! `δ` carries everything that model leaves out: the sampling's lag (ZOH and count difference,
//! about `ω Ts`), unmodelled modes, and the estimate's own scatter — the "sampling effects or
//! measurement noise" of 001 Sec. 3.
//!
//! # Bound
//! At each measured bin `m`, `d_m = |G_meas(ω_m)/P1(iω_m) − 1| + 2 σ_m` with `σ_m` the relative
//! standard error of the estimate ([`crate::spectra::Frf::rel_std`]; two of them, about 95 %
//! one-sided). On a logarithmic grid of [`POINTS_PER_DECADE`] points per decade from the third
//! bin to the last, the bound at `ω_g` is the largest `d_m` over the bins within a third of an
//! octave (`ω_g 2^{±1/6}`; the nearest bin when none lies there), capped at [`MAX_DELTA`].

use crate::fit::Params;
use crate::spectra::Frf;
use serde::{Deserialize, Serialize};

/// Grid points per decade.
pub const POINTS_PER_DECADE: usize = 20;
/// Cap of the bound (a bin with no coherence gives no information, not an infinity).
pub const MAX_DELTA: f64 = 1e3;

/// `|δ(iω)|` on a frequency grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Uncertainty {
    /// Grid frequencies (rad/s), increasing.
    pub w: Vec<f64>,
    /// The smoothed upper bound of `|δ(iω)|` at each (1).
    pub delta: Vec<f64>,
}

/// The bound of `frf` against the nominal plant `p` (module doc).
pub fn bound(frf: &Frf, p: &Params) -> Uncertainty {
    let d: Vec<f64> = (0..frf.w.len())
        .map(|m| {
            let x = (frf.g[m] / p.continuous(frf.w[m]) - 1.0).norm() + 2.0 * frf.rel_std(m);
            if x.is_finite() {
                x.min(MAX_DELTA)
            } else {
                MAX_DELTA
            }
        })
        .collect();
    let (lo, hi) = (frf.w[2.min(frf.w.len() - 1)], frf.w[frf.w.len() - 1]);
    let decades = (hi / lo).log10();
    let n = ((decades * POINTS_PER_DECADE as f64).ceil() as usize).max(1) + 1;
    let half = 2f64.powf(1.0 / 6.0);
    let mut w = Vec::with_capacity(n);
    let mut delta = Vec::with_capacity(n);
    for i in 0..n {
        let wg = lo * (hi / lo).powf(i as f64 / (n - 1) as f64);
        let (a, b) = (frf.w.partition_point(|&x| x < wg / half), frf.w.partition_point(|&x| x <= wg * half));
        let v = if a < b {
            d[a..b].iter().copied().fold(0.0, f64::max)
        } else {
            let k = frf.w.partition_point(|&x| x < wg).min(frf.w.len() - 1);
            let k = if k > 0 && (frf.w[k] - wg).abs() > (wg - frf.w[k - 1]).abs() { k - 1 } else { k };
            d[k]
        };
        w.push(wg);
        delta.push(v);
    }
    Uncertainty { w, delta }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectra::Estimator;
    use nalgebra::Complex;

    #[test]
    fn bound_covers_a_known_relative_error_and_is_zero_free_of_it() {
        let p = Params { jm: 0.01, jl: 0.03, ks: 300.0, b: 0.05, bm: 0.001, bl: 0.001 };
        let w: Vec<f64> = (1..1000).map(|m| m as f64 * 3.0).collect();
        // a measured response 10 % above the model above 1000 rad/s, exact below; coherence 1
        let g = w.iter().map(|&x| p.continuous(x) * if x > 1000.0 { 1.1 } else { 1.0 }).collect();
        let n = w.len();
        let frf = Frf {
            w,
            g,
            coherence: vec![1.0; n],
            input_power: vec![1.0; n],
            segments: 10,
            nfft: 2048,
            ts: 1e-3,
            estimator: Estimator::H1,
        };
        let u = bound(&frf, &p);
        assert!(u.w.windows(2).all(|x| x[1] > x[0]));
        for (w, d) in u.w.iter().zip(&u.delta) {
            if *w > 1000.0 * 2f64.powf(1.0 / 6.0) {
                assert!((d - 0.1).abs() < 1e-12, "ω = {w}: {d}");
            } else if *w < 1000.0 / 2f64.powf(1.0 / 6.0) {
                assert!(*d < 1e-12, "ω = {w}: {d}");
            }
        }
        // a bin without coherence: capped, not infinite
        let mut frf = frf;
        frf.coherence[500] = 0.0;
        frf.g[500] = Complex::new(f64::NAN, 0.0);
        assert!(bound(&frf, &p).delta.iter().all(|d| d.is_finite() && *d <= MAX_DELTA));
    }
}
