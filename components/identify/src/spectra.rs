//! Frequency-response estimates from a record: Welch-averaged spectra, the H1 estimate with its
//! coherence (open loop) and the closed-loop estimate through the excitation.
//!
//! # Welch averaging
//! The record is cut into `K` segments of `N` samples ([`Welch::nfft`]) overlapping by
//! [`Welch::OVERLAP`] = 50 %; each segment has its mean removed and is multiplied by the periodic
//! Hann window `w_n = sin²(π n/N)`, then transformed by a real FFT (`realfft`). With `X_k`, `Y_k`
//! the transforms of segment `k`, the spectra at bin `m` (frequency `ω_m = 2π m/(N Ts)`,
//! `m = 1 … N/2 − 1`; DC and Nyquist are dropped) are averaged as
//!
//! ```text
//! S_xy(ω_m) = (1/K) Σ_k conj(X_k(m)) Y_k(m)
//! ```
//!
//! (the common scale of a spectral density cancels in every ratio below).
//!
//! # Open loop: H1 (input `u`, output `y`)
//! ```text
//! G(iω) = S_uy/S_uu,   γ²(ω) = |S_uy|²/(S_uu S_yy) ∈ [0, 1]
//! ```
//! unbiased by noise on `y` (the encoder's quantization) as long as `u` is noise-free and not fed
//! back from `y`.
//!
//! # Closed loop: S_Ey/S_Eu (excitation `e` added to the torque)
//! With a controller in the loop `u` depends on the measurement noise and H1 is biased toward
//! `−1/C`. The excitation is independent of the noise, so
//!
//! ```text
//! G(iω) = S_ey/S_eu,   1/γ² = 1/γ²_ey + 1/γ²_eu − 1
//! ```
//!
//! where the combined coherence adds the relative variances `(1 − γ²)/γ²` of the two estimates
//! (Bendat & Piersol: the relative standard error of an estimate with coherence `γ²` over `K`
//! averages is `√((1 − γ²)/(2 K γ²))`, [`Frf::rel_std`]).

use crate::error::IdentifyError;
use nalgebra::Complex;
use realfft::RealFftPlanner;

/// Welch averaging settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welch {
    /// Segment length `N` (samples, a power of two).
    pub nfft: usize,
}

impl Welch {
    /// Overlap of consecutive segments (fraction of `N`).
    pub const OVERLAP: f64 = 0.5;
    /// Fewest segments the average needs (the coherence of fewer is biased toward 1).
    pub const MIN_SEGMENTS: usize = 8;
    /// Smallest segment length.
    pub const MIN_NFFT: usize = 64;
    /// Largest segment length.
    pub const MAX_NFFT: usize = 1 << 20;

    /// The default for `n` samples: the largest power of two `N ≤ n/8` in `[256, 8192]`
    /// (about 15 segments at 50 % overlap), e.g. `N = 2048` for 20 000 samples.
    pub fn for_len(n: usize) -> Welch {
        let mut nfft = 256;
        while nfft * 2 <= n / 8 && nfft < 8192 {
            nfft *= 2;
        }
        Welch { nfft }
    }

    /// Segment starts for `n` samples.
    fn starts(&self, n: usize) -> Vec<usize> {
        let hop = ((self.nfft as f64) * (1.0 - Self::OVERLAP)) as usize;
        (0..).map(|k| k * hop).take_while(|s| s + self.nfft <= n).collect()
    }

    /// Check `nfft` against `n` samples.
    fn check(&self, n: usize) -> Result<usize, IdentifyError> {
        if !self.nfft.is_power_of_two() || !(Self::MIN_NFFT..=Self::MAX_NFFT).contains(&self.nfft) {
            return Err(IdentifyError::BadOption {
                name: "nfft",
                value: self.nfft as f64,
                allowed: "a power of two in [64, 1048576]",
            });
        }
        let k = self.starts(n).len();
        if k < Self::MIN_SEGMENTS {
            return Err(IdentifyError::TooShort {
                what: format!(
                    "{n} samples give {k} segments of {} samples at 50 % overlap, at least {} are needed \
                     (a longer record, or a smaller nfft at a coarser resolution)",
                    self.nfft,
                    Self::MIN_SEGMENTS
                ),
            });
        }
        Ok(k)
    }
}

/// The estimator a response came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Estimator {
    /// Open loop: `S_uy/S_uu`.
    H1,
    /// Closed loop: `S_ey/S_eu`.
    #[serde(rename = "S_ey/S_eu")]
    ClosedLoop,
}

/// An estimated frequency response from the torque command to the measured speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Frf {
    /// Frequencies `ω_m` (rad/s), increasing.
    pub w: Vec<f64>,
    /// The response `G(iω_m)` ((rad/s)/(N·m)).
    pub g: Vec<Complex<f64>>,
    /// Coherence `γ²(ω_m)` (module doc).
    pub coherence: Vec<f64>,
    /// The averaged power of the excitation (`u` for H1, `e` closed loop) per bin (arbitrary scale).
    pub input_power: Vec<f64>,
    /// Segments averaged `K`.
    pub segments: usize,
    /// Segment length `N`.
    pub nfft: usize,
    /// Sample time (s).
    pub ts: f64,
    /// Which estimate.
    pub estimator: Estimator,
}

impl Frf {
    /// Relative standard error `√((1 − γ²)/(2 K γ²))` of `G` at bin `m` (∞ where `γ² = 0`).
    pub fn rel_std(&self, m: usize) -> f64 {
        let c = self.coherence[m].clamp(0.0, 1.0);
        ((1.0 - c) / (2.0 * self.segments as f64 * c)).sqrt()
    }
}

/// `s[i][j][m] = S_{x_i x_j}(ω_m)` for `i ≤ j` (the rest is empty).
type CrossSpectra = Vec<Vec<Vec<Complex<f64>>>>;

/// Averaged auto and cross spectra of several signals and the number of segments.
fn cross_spectra(
    x: &[&[f64]],
    welch: &Welch,
    deadline: Option<std::time::Instant>,
) -> Result<(CrossSpectra, usize), IdentifyError> {
    let n = x[0].len();
    let k = welch.check(n)?;
    let nfft = welch.nfft;
    let bins = nfft / 2 - 1;
    let window: Vec<f64> = (0..nfft).map(|i| (std::f64::consts::PI * i as f64 / nfft as f64).sin().powi(2)).collect();
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(nfft);
    let mut buf = fft.make_input_vec();
    let mut spec: Vec<Vec<Complex<f64>>> = vec![fft.make_output_vec(); x.len()];
    let zero = vec![Complex::new(0.0, 0.0); bins];
    let mut s = vec![vec![zero; x.len()]; x.len()];
    for (done, start) in welch.starts(n).into_iter().enumerate() {
        if deadline.is_some_and(|d| std::time::Instant::now() >= d) {
            return Err(IdentifyError::TimeLimit { done, segments: k });
        }
        for (c, sig) in x.iter().enumerate() {
            let seg = &sig[start..start + nfft];
            let mean = seg.iter().sum::<f64>() / nfft as f64;
            for ((b, v), w) in buf.iter_mut().zip(seg).zip(&window) {
                *b = (v - mean) * w;
            }
            fft.process(&mut buf, &mut spec[c]).map_err(|e| IdentifyError::TooShort { what: e.to_string() })?;
        }
        for i in 0..x.len() {
            for j in i..x.len() {
                for m in 0..bins {
                    s[i][j][m] += spec[i][m + 1].conj() * spec[j][m + 1];
                }
            }
        }
    }
    Ok((s, k))
}

fn bin_freqs(nfft: usize, ts: f64) -> Vec<f64> {
    (1..nfft / 2).map(|m| 2.0 * std::f64::consts::PI * m as f64 / (nfft as f64 * ts)).collect()
}

fn coh(sxy: Complex<f64>, sxx: f64, syy: f64) -> f64 {
    if sxx > 0.0 && syy > 0.0 {
        (sxy.norm_sqr() / (sxx * syy)).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The estimate `g` with its `coherence` over the bins of `welch`, the input power being the
/// real part of the first signal's auto-spectrum `s00`, from `k` segments.
fn frf(
    g: Vec<Complex<f64>>,
    coherence: Vec<f64>,
    s00: &[Complex<f64>],
    k: usize,
    welch: &Welch,
    ts: f64,
    estimator: Estimator,
) -> Frf {
    Frf {
        w: bin_freqs(welch.nfft, ts),
        g,
        coherence,
        input_power: s00.iter().map(|z| z.re).collect(),
        segments: k,
        nfft: welch.nfft,
        ts,
        estimator,
    }
}

/// The open-loop H1 estimate `S_uy/S_uu` of `y` over `u` (module doc).
pub fn h1(u: &[f64], y: &[f64], ts: f64, welch: &Welch) -> Result<Frf, IdentifyError> {
    h1_until(u, y, ts, welch, None)
}

/// [`h1`], stopped with [`IdentifyError::TimeLimit`] at the first segment begun after `deadline`.
pub fn h1_until(
    u: &[f64],
    y: &[f64],
    ts: f64,
    welch: &Welch,
    deadline: Option<std::time::Instant>,
) -> Result<Frf, IdentifyError> {
    let (s, k) = cross_spectra(&[u, y], welch, deadline)?;
    let bins = s[0][0].len();
    let (g, coherence): (Vec<_>, Vec<_>) = (0..bins)
        .map(|m| {
            let (suu, syy, suy) = (s[0][0][m].re, s[1][1][m].re, s[0][1][m]);
            (if suu > 0.0 { suy / suu } else { Complex::new(f64::NAN, f64::NAN) }, coh(suy, suu, syy))
        })
        .unzip();
    Ok(frf(g, coherence, &s[0][0], k, welch, ts, Estimator::H1))
}

/// The closed-loop estimate `S_ey/S_eu` with the excitation `e` (module doc).
pub fn closed_loop(e: &[f64], u: &[f64], y: &[f64], ts: f64, welch: &Welch) -> Result<Frf, IdentifyError> {
    closed_loop_until(e, u, y, ts, welch, None)
}

/// [`closed_loop`], stopped with [`IdentifyError::TimeLimit`] at the first segment begun after
/// `deadline`.
pub fn closed_loop_until(
    e: &[f64],
    u: &[f64],
    y: &[f64],
    ts: f64,
    welch: &Welch,
    deadline: Option<std::time::Instant>,
) -> Result<Frf, IdentifyError> {
    let (s, k) = cross_spectra(&[e, u, y], welch, deadline)?;
    let bins = s[0][0].len();
    let (g, coherence): (Vec<_>, Vec<_>) = (0..bins)
        .map(|m| {
            let (see, suu, syy) = (s[0][0][m].re, s[1][1][m].re, s[2][2][m].re);
            let (seu, sey) = (s[0][1][m], s[0][2][m]);
            let g = if seu.norm() > 0.0 { sey / seu } else { Complex::new(f64::NAN, f64::NAN) };
            let (a, b) = (coh(sey, see, syy), coh(seu, see, suu));
            (g, if a > 0.0 && b > 0.0 { (1.0 / (1.0 / a + 1.0 / b - 1.0)).clamp(0.0, 1.0) } else { 0.0 })
        })
        .unzip();
    Ok(frf(g, coherence, &s[0][0], k, welch, ts, Estimator::ClosedLoop))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic white sequence (xorshift, uniform in [−1, 1]).
    fn white(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect()
    }

    /// The deadline is looked at before every segment: passed, the spectra stop with the count of
    /// segments done (none here) instead of averaging the record to its end; a later one is not met.
    #[test]
    fn a_passed_deadline_stops_the_spectra_before_the_next_segment() {
        let (u, e) = (white(40_000, 3), white(40_000, 5));
        let w = Welch::for_len(u.len());
        let past = Some(std::time::Instant::now());
        let err = h1_until(&u, &u, 1e-3, &w, past).unwrap_err();
        assert!(matches!(err, IdentifyError::TimeLimit { done: 0, segments: 18 }), "{err}");
        assert!(err.to_string().contains("after 0 of 18 Welch segments"), "{err}");
        let err = closed_loop_until(&e, &u, &u, 1e-3, &w, past).unwrap_err();
        assert!(matches!(err, IdentifyError::TimeLimit { done: 0, segments: 18 }), "{err}");
        let later = Some(std::time::Instant::now() + std::time::Duration::from_secs(3600));
        assert_eq!(h1_until(&u, &u, 1e-3, &w, later).unwrap().segments, 18);
    }

    #[test]
    fn h1_of_a_first_order_filter_is_its_transfer_function() {
        // y_k = a y_{k−1} + u_{k−1}: G(z) = z⁻¹/(1 − a z⁻¹), exact for any input.
        let (n, a, ts) = (40_000, 0.9, 1e-3);
        let u = white(n, 7);
        let mut y = vec![0.0; n];
        for k in 1..n {
            y[k] = a * y[k - 1] + u[k - 1];
        }
        let f = h1(&u, &y, ts, &Welch::for_len(n)).unwrap();
        assert_eq!((f.nfft, f.segments), (4096, 18));
        for m in (5..f.w.len()).step_by(97) {
            let z = Complex::from_polar(1.0, f.w[m] * ts);
            let want = 1.0 / (z - a);
            assert!((f.g[m] / want - 1.0).norm() < 0.02, "bin {m}: {} vs {want}", f.g[m]);
            assert!(f.coherence[m] > 0.99, "noise-free output: γ² = {}", f.coherence[m]);
        }
    }

    #[test]
    fn closed_loop_estimate_removes_the_feedback_bias_that_h1_has() {
        // Plant x_k = 0.9 x_{k−1} + 0.5 u_{k−1}, measured y_k = x_k + v_k, controller u_k = −0.5 y_k + e_k.
        let (n, ts) = (60_000, 1e-3);
        let (e, v) = (white(n, 3), white(n, 11));
        let (mut u, mut x, mut y) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 0..n {
            if k > 0 {
                x[k] = 0.9 * x[k - 1] + 0.5 * u[k - 1];
            }
            y[k] = x[k] + 0.3 * v[k];
            u[k] = -0.5 * y[k] + e[k];
        }
        let w = Welch::for_len(n);
        let (cl, ol) = (closed_loop(&e, &u, &y, ts, &w).unwrap(), h1(&u, &y, ts, &w).unwrap());
        // H1 → (G S_ee − C·0.09 S_vv)/(S_ee + C²·0.09 S_vv): above ω = 1000 rad/s (G ≈ −0.26 at Nyquist)
        // it is pulled toward −1/C by up to 14 %; the scatter of
        // both estimates (γ² ≈ 0.5) averages out over the 1700 bins, the bias does not.
        let bins: Vec<usize> = (0..cl.w.len()).filter(|&m| cl.w[m] > 1000.0).collect();
        let mean = |f: &Frf| {
            let sum: f64 =
                bins.iter().map(|&m| (f.g[m] / (0.5 / (Complex::from_polar(1.0, f.w[m] * ts) - 0.9)) - 1.0).re).sum();
            sum / bins.len() as f64
        };
        let (bias_cl, bias_ol) = (mean(&cl), mean(&ol));
        assert!(bias_cl.abs() < 0.02, "closed-loop estimate biased by {bias_cl}");
        assert!(bias_ol > 0.05, "H1 is biased by the feedback of the noise: {bias_ol}");
    }

    #[test]
    fn too_few_segments_and_bad_nfft_are_errors() {
        let u = white(1000, 1);
        assert!(matches!(h1(&u, &u, 1e-3, &Welch { nfft: 512 }), Err(IdentifyError::TooShort { .. })));
        assert!(matches!(h1(&u, &u, 1e-3, &Welch { nfft: 100 }), Err(IdentifyError::BadOption { .. })));
    }
}
