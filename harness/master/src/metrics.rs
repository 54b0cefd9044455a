//! Time-series metrics for experiment assertions.
//!
//! # Step response ([`step_info`], after python-control's `step_info`)
//! Samples with `t ≥ t_step` are used; times are measured from `t_step`. With the initial value
//! `y0` (default: the first used sample), the final value `y_f` (default: the last sample — the
//! `yfinal` of python-control) and `Δ = y_f − y0 ≠ 0`, the normalized response is
//! `z(t) = (y(t) − y0)/Δ` (so it rises from 0 to 1 whatever the sign of the step):
//!
//! ```text
//! rise_time     = t(z reaches r_hi) − t(z reaches r_lo)       (default r = [0.1, 0.9])
//! settling_time = first t after which |y − y_f| ≤ s·|Δ| for good (default s = 0.02)
//! overshoot     = 100·max(0, max z − 1)   [%]
//! undershoot    = 100·max(0, −min z)      [%]
//! peak, peak_time = y and t at max z
//! steady_state  = the last sample;  ss_error = y_f − steady_state (0 when y_f is not given)
//! settling_min/max = min/max of y from the r_hi crossing on
//! ```
//!
//! Crossing times are linearly interpolated between samples (python-control takes the sample
//! time; with 1 ms sampling the difference is below one sample). A level never reached gives
//! `+∞` (so any assertion on it fails), never `NaN`.
//!
//! # Window statistics
//! [`mean`], [`rms`], [`std()`] (population, `1/N`), [`peak_to_peak`] are sample statistics:
//! recorder grids are uniform, so they equal the time averages up to the end-point weight `1/N`.
//! [`frac_at_limit`]: fraction of samples with `|y| ≥ limit − tol`.
//!
//! # Oscillation ([`oscillation`])
//! With `level` (default: the mean) and a dead band `band` (default 2 % of the peak-to-peak):
//! `crossings` = sign changes of `y − level` counted only between samples outside the band;
//! `p2p`, `amplitude = p2p/2`; `tv_ratio = Σ|y_{k+1} − y_k| / |y_last − y_first|` (total variation
//! over net change: 1 for a monotone signal, large for an oscillating one; `+∞` when the net change
//! is 0 and the signal moves).

use thiserror::Error;

/// Invalid input of a metric.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MetricError {
    /// No samples (in the window, or at or after `t_step`).
    #[error("{metric}: the series is empty{why}")]
    Empty {
        /// The metric, e.g. `step_info`, `rms`.
        metric: &'static str,
        /// Where the samples were looked for, e.g. ` after t_step = 2 (last time 1.5)`; may be empty.
        why: String,
    },
    /// Time and value arrays of different lengths.
    #[error("{metric}: time and value arrays differ in length ({t} vs {y})")]
    Length {
        /// The metric.
        metric: &'static str,
        /// Number of times.
        t: usize,
        /// Number of values.
        y: usize,
    },
    /// A NaN or infinite sample.
    #[error("{metric}: value {value} at t = {t} is not finite")]
    NonFinite {
        /// The metric.
        metric: &'static str,
        /// Time of the sample (s); NaN for the window statistics, which get no times.
        t: f64,
        /// The sample.
        value: f64,
    },
    /// An option out of its range.
    #[error("{metric}: option '{name}' = {value} is out of range: {allowed}")]
    Option {
        /// The metric.
        metric: &'static str,
        /// Name of the option, e.g. `settling`, `limit`.
        name: &'static str,
        /// The value given (for `rise`, its lower limit).
        value: f64,
        /// The allowed range, e.g. `0 < settling < 1`.
        allowed: &'static str,
    },
    /// `step_info` of a series whose final value equals its initial value (`Δ = 0`).
    #[error("step_info: final value {y_final} equals the initial value {y0}: no step to measure")]
    NoStep {
        /// Initial value `y0`.
        y0: f64,
        /// Final value `y_f`.
        y_final: f64,
    },
}

/// Options of [`step_info`] (named thresholds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOptions {
    /// Step time (s): samples before it are dropped, times are measured from it; default the first time.
    pub t_step: Option<f64>,
    /// Initial value `y0`; default the first sample at or after `t_step`.
    pub y0: Option<f64>,
    /// Final value `y_f`; default the last sample (then `ss_error` is 0).
    pub y_final: Option<f64>,
    /// Settling band relative to `|Δ|` (default 0.02).
    pub settling: f64,
    /// Rise-time limits relative to `Δ` (default 0.1, 0.9).
    pub rise: (f64, f64),
}

impl Default for StepOptions {
    fn default() -> Self {
        StepOptions { t_step: None, y0: None, y_final: None, settling: 0.02, rise: (0.1, 0.9) }
    }
}

/// Result of [`step_info`] (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Time from `z = r_lo` to `z = r_hi` (s); `+∞` if `r_hi` is never reached.
    pub rise_time: f64,
    /// Time from `t_step` after which `|y − y_f| ≤ s·|Δ|` for good (s); 0 if always inside,
    /// `+∞` if the last sample is outside the band.
    pub settling_time: f64,
    /// The last sample is inside the settling band.
    pub settled: bool,
    /// Minimum of `y` from the `r_hi` crossing on; `+∞` if `r_hi` is never reached.
    pub settling_min: f64,
    /// Maximum of `y` from the `r_hi` crossing on; `−∞` if `r_hi` is never reached.
    pub settling_max: f64,
    /// `100·max(0, max z − 1)` (% of `|Δ|`).
    pub overshoot: f64,
    /// `100·max(0, −min z)` (% of `|Δ|`): the initial move against the step.
    pub undershoot: f64,
    /// `y` at the maximum of `z`.
    pub peak: f64,
    /// Time of the peak, from `t_step` (s).
    pub peak_time: f64,
    /// The last sample.
    pub steady_state: f64,
    /// `y_f − steady_state`; 0 when `y_final` is not given.
    pub ss_error: f64,
}

fn check(metric: &'static str, t: &[f64], y: &[f64]) -> Result<(), MetricError> {
    if t.len() != y.len() {
        return Err(MetricError::Length { metric, t: t.len(), y: y.len() });
    }
    if y.is_empty() {
        return Err(MetricError::Empty { metric, why: String::new() });
    }
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(MetricError::NonFinite { metric, t: t[i], value: y[i] });
    }
    Ok(())
}

/// First time `z` reaches `level` (from below), interpolated; `+∞` if never.
fn first_reach(t: &[f64], z: &[f64], level: f64) -> f64 {
    if z[0] >= level {
        return t[0];
    }
    for k in 1..z.len() {
        if z[k] >= level {
            let f = (level - z[k - 1]) / (z[k] - z[k - 1]);
            return t[k - 1] + f * (t[k] - t[k - 1]);
        }
    }
    f64::INFINITY
}

/// Step-response characteristics (module doc).
pub fn step_info(t: &[f64], y: &[f64], o: &StepOptions) -> Result<StepInfo, MetricError> {
    const M: &str = "step_info";
    check(M, t, y)?;
    let bad = |name, value, allowed| MetricError::Option { metric: M, name, value, allowed };
    if !(o.settling > 0.0 && o.settling < 1.0) {
        return Err(bad("settling", o.settling, "0 < settling < 1"));
    }
    if !(0.0 <= o.rise.0 && o.rise.0 < o.rise.1 && o.rise.1 <= 1.0) {
        return Err(bad("rise", o.rise.0, "rise = [lo, hi] with 0 <= lo < hi <= 1"));
    }
    let ts = o.t_step.unwrap_or(t[0]);
    if !ts.is_finite() {
        return Err(bad("t_step", ts, "finite"));
    }
    let i0 = t.iter().position(|&x| x >= ts - 1e-12 * ts.abs().max(1.0)).ok_or_else(|| MetricError::Empty {
        metric: M,
        why: format!(" after t_step = {ts} (last time {})", t[t.len() - 1]),
    })?;
    let (t, y) = (&t[i0..], &y[i0..]);
    let y0 = o.y0.unwrap_or(y[0]);
    let yf = o.y_final.unwrap_or(y[y.len() - 1]);
    for (name, v) in [("y0", y0), ("final", yf)] {
        if !v.is_finite() {
            return Err(bad(name, v, "finite"));
        }
    }
    let d = yf - y0;
    if d == 0.0 {
        return Err(MetricError::NoStep { y0, y_final: yf });
    }
    let z: Vec<f64> = y.iter().map(|v| (v - y0) / d).collect();
    let tr = |x: f64| x - ts;
    let t_lo = first_reach(t, &z, o.rise.0);
    let t_hi = first_reach(t, &z, o.rise.1);
    let rise_time = t_hi - t_lo;
    let band = o.settling * d.abs();
    let outside = y.iter().rposition(|v| (v - yf).abs() > band);
    let (settling_time, settled) = match outside {
        None => (0.0, true),
        Some(k) if k + 1 == y.len() => (f64::INFINITY, false),
        Some(k) => {
            // interpolate where |y - yf| crosses the band between samples k and k+1
            let (ea, eb) = ((y[k] - yf).abs(), (y[k + 1] - yf).abs());
            let f = if ea > eb { ((ea - band) / (ea - eb)).clamp(0.0, 1.0) } else { 1.0 };
            (tr(t[k] + f * (t[k + 1] - t[k])), true)
        }
    };
    let (kmax, zmax) =
        z.iter().copied().enumerate().fold((0, f64::NEG_INFINITY), |a, (k, v)| if v > a.1 { (k, v) } else { a });
    let zmin = z.iter().copied().fold(f64::INFINITY, f64::min);
    let k_hi = z.iter().position(|&v| v >= o.rise.1);
    let (smin, smax) = match k_hi {
        Some(k) => y[k..].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| (a.0.min(v), a.1.max(v))),
        None => (f64::INFINITY, f64::NEG_INFINITY),
    };
    let last = y[y.len() - 1];
    Ok(StepInfo {
        rise_time,
        settling_time,
        settled,
        settling_min: smin,
        settling_max: smax,
        overshoot: 100.0 * (zmax - 1.0).max(0.0),
        undershoot: 100.0 * (-zmin).max(0.0),
        peak: y[kmax],
        peak_time: tr(t[kmax]),
        steady_state: last,
        ss_error: if o.y_final.is_some() { yf - last } else { 0.0 },
    })
}

fn nonempty(metric: &'static str, y: &[f64]) -> Result<(), MetricError> {
    if y.is_empty() {
        return Err(MetricError::Empty { metric, why: " (check the window)".into() });
    }
    if let Some(v) = y.iter().find(|v| !v.is_finite()) {
        return Err(MetricError::NonFinite { metric, t: f64::NAN, value: *v });
    }
    Ok(())
}

/// Sample mean.
pub fn mean(y: &[f64]) -> Result<f64, MetricError> {
    nonempty("mean", y)?;
    Ok(y.iter().sum::<f64>() / y.len() as f64)
}

/// Root mean square `√(Σ y²/N)`.
pub fn rms(y: &[f64]) -> Result<f64, MetricError> {
    nonempty("rms", y)?;
    Ok((y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64).sqrt())
}

/// Population standard deviation `√(Σ (y − ȳ)²/N)`.
pub fn std(y: &[f64]) -> Result<f64, MetricError> {
    nonempty("std", y)?;
    let m = mean(y)?;
    Ok((y.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / y.len() as f64).sqrt())
}

/// `max − min`.
pub fn peak_to_peak(y: &[f64]) -> Result<f64, MetricError> {
    nonempty("peak_to_peak", y)?;
    let (lo, hi) = y.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| (a.0.min(v), a.1.max(v)));
    Ok(hi - lo)
}

/// Fraction of samples with `|y| ≥ limit − tol` (`limit > 0`, `tol ≥ 0`).
pub fn frac_at_limit(y: &[f64], limit: f64, tol: f64) -> Result<f64, MetricError> {
    const M: &str = "frac_at_limit";
    nonempty(M, y)?;
    if !(limit.is_finite() && limit > 0.0) {
        return Err(MetricError::Option { metric: M, name: "limit", value: limit, allowed: "finite and > 0" });
    }
    if !(tol.is_finite() && tol >= 0.0 && tol < limit) {
        return Err(MetricError::Option { metric: M, name: "tol", value: tol, allowed: "0 <= tol < limit" });
    }
    Ok(y.iter().filter(|v| v.abs() >= limit - tol).count() as f64 / y.len() as f64)
}

/// Result of [`oscillation`] (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillation {
    /// Sign changes of `y − level`, counted between samples outside the dead band.
    pub crossings: i64,
    /// Peak-to-peak `max y − min y`.
    pub p2p: f64,
    /// `p2p/2`.
    pub amplitude: f64,
    /// Total variation over net change `Σ|y_{k+1} − y_k| / |y_last − y_first|`: 1 for a
    /// monotone signal; `+∞` when the signal moves and ends where it began.
    pub tv_ratio: f64,
}

/// Oscillation measures (module doc); `level`, `band` default to the mean and 2 % of the peak-to-peak.
pub fn oscillation(y: &[f64], level: Option<f64>, band: Option<f64>) -> Result<Oscillation, MetricError> {
    const M: &str = "oscillation";
    nonempty(M, y)?;
    let p2p = peak_to_peak(y)?;
    let level = match level {
        Some(l) => l,
        None => mean(y)?,
    };
    let band = band.unwrap_or(0.02 * p2p);
    if !(band.is_finite() && band >= 0.0) {
        return Err(MetricError::Option { metric: M, name: "band", value: band, allowed: "finite and >= 0" });
    }
    let mut crossings = 0;
    let mut side = 0i8;
    for v in y {
        let e = v - level;
        let s = if e > band {
            1
        } else if e < -band {
            -1
        } else {
            0
        };
        if s != 0 {
            if side != 0 && s != side {
                crossings += 1;
            }
            side = s;
        }
    }
    let tv: f64 = y.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
    let net = (y[y.len() - 1] - y[0]).abs();
    let tv_ratio = if net > 0.0 {
        tv / net
    } else if tv > 0.0 {
        f64::INFINITY
    } else {
        1.0
    };
    Ok(Oscillation { crossings, p2p, amplitude: 0.5 * p2p, tv_ratio })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn grid(t_end: f64, dt: f64) -> Vec<f64> {
        (0..=((t_end / dt).round() as usize)).map(|k| k as f64 * dt).collect()
    }

    #[test]
    fn first_order_step_rise_is_t_ln9_and_settling_is_t_ln50() {
        // y = A(1 − e^{−t/T}): z = 0.1 at T ln(10/9), 0.9 at T ln 10 → rise T ln 9; 2 % band at T ln 50.
        let (tc, a) = (0.3, 2.5);
        let t = grid(5.0, 1e-4);
        let y: Vec<f64> = t.iter().map(|t| a * (1.0 - (-t / tc).exp())).collect();
        let o = StepOptions { y_final: Some(a), ..Default::default() };
        let i = step_info(&t, &y, &o).unwrap();
        assert!((i.rise_time - tc * 9f64.ln()).abs() < 1e-6, "{}", i.rise_time);
        assert!((i.settling_time - tc * 50f64.ln()).abs() < 1e-6, "{}", i.settling_time);
        assert_eq!(i.overshoot, 0.0);
        assert_eq!(i.undershoot, 0.0);
        assert!(i.settled);
        assert!((i.ss_error - a * (-5.0 / tc).exp()).abs() < 1e-9);
        let o5 = StepOptions { y_final: Some(a), settling: 0.05, ..Default::default() };
        assert!((step_info(&t, &y, &o5).unwrap().settling_time - tc * 20f64.ln()).abs() < 1e-6);
    }

    fn second_order(zeta: f64, wn: f64, t: f64) -> f64 {
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let phi = (1.0 - zeta * zeta).sqrt().atan2(zeta);
        1.0 - (-zeta * wn * t).exp() * (wd * t + phi).sin() / (1.0 - zeta * zeta).sqrt()
    }

    #[test]
    fn second_order_overshoot_and_peak_time_match_the_closed_forms() {
        // Mp = exp(−πζ/√(1−ζ²)), t_p = π/(ω_n √(1−ζ²)); a negative step, delayed by 0.5 s, from y0 = 3.
        for (zeta, wn) in [(0.2, 2.0), (0.5, 1.0), (0.7, 5.0)] {
            let t = grid(40.0 / (zeta * wn), 1e-3 / wn);
            let y: Vec<f64> =
                t.iter().map(|&t| if t < 0.5 { 3.0 } else { 3.0 - 4.0 * second_order(zeta, wn, t - 0.5) }).collect();
            let o = StepOptions { t_step: Some(0.5), y_final: Some(-1.0), ..Default::default() };
            let i = step_info(&t, &y, &o).unwrap();
            let mp = 100.0 * (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
            let tp = PI / (wn * (1.0 - zeta * zeta).sqrt());
            assert!((i.overshoot - mp).abs() < 1e-4, "ζ = {zeta}: {} vs {mp}", i.overshoot);
            assert!((i.peak_time - tp).abs() < 2e-3 / wn, "ζ = {zeta}: {} vs {tp}", i.peak_time);
            assert!((i.peak - (3.0 - 4.0 * (1.0 + mp / 100.0))).abs() < 1e-6);
            // settling: bounded by the envelope, and the analytic response is inside the band after it
            let env = (50.0 / (1.0 - zeta * zeta).sqrt()).ln() / (zeta * wn);
            assert!(i.settling_time <= env + 1e-9 && i.settling_time > 0.5 * env, "{} vs {env}", i.settling_time);
            assert!((second_order(zeta, wn, i.settling_time) - 1.0).abs() > 0.02 - 1e-5);
            assert!((1..2000)
                .all(|k| (second_order(zeta, wn, i.settling_time + k as f64 * 1e-2) - 1.0).abs() <= 0.02 + 1e-9));
        }
    }

    #[test]
    fn never_settled_and_never_risen_are_infinite_not_nan() {
        let t = grid(1.0, 1e-2);
        let y: Vec<f64> = t.iter().map(|t| 0.5 * t).collect();
        let i = step_info(&t, &y, &StepOptions { y_final: Some(1.0), ..Default::default() }).unwrap();
        assert_eq!(i.rise_time, f64::INFINITY);
        assert!(!i.settled && i.settling_time == f64::INFINITY);
        let flat = vec![1.0; t.len()];
        assert!(matches!(step_info(&t, &flat, &StepOptions::default()), Err(MetricError::NoStep { .. })));
        let mut nan = y.clone();
        nan[3] = f64::NAN;
        assert!(matches!(step_info(&t, &nan, &StepOptions::default()), Err(MetricError::NonFinite { .. })));
    }

    #[test]
    fn sine_statistics_over_whole_periods() {
        // A sin(2πft) + c over 10 periods: mean c, std A/√2, rms √(c² + A²/2), p2p 2A,
        // |sin| ≥ 1/2 for 2/3 of the time, 2 level crossings per period.
        let (a, c, f) = (2.0, 0.5, 5.0);
        let t: Vec<f64> = (0..100_000).map(|k| k as f64 * 2.0 / 100_000.0).collect();
        let y: Vec<f64> = t.iter().map(|t| c + a * (2.0 * PI * f * t).sin()).collect();
        assert!((mean(&y).unwrap() - c).abs() < 1e-9);
        assert!((std(&y).unwrap() - a / 2f64.sqrt()).abs() < 1e-9);
        assert!((rms(&y).unwrap() - (c * c + a * a / 2.0).sqrt()).abs() < 1e-9);
        assert!((peak_to_peak(&y).unwrap() - 2.0 * a).abs() < 1e-6);
        let s: Vec<f64> = y.iter().map(|v| v - c).collect();
        assert!((frac_at_limit(&s, a / 2.0, 0.0).unwrap() - 2.0 / 3.0).abs() < 1e-4);
        let o = oscillation(&y, None, None).unwrap();
        assert!((o.crossings - 20).abs() <= 1, "{}", o.crossings);
        assert!((o.amplitude - a).abs() < 1e-6);
        // a monotone signal: no crossings of its mean beyond one, tv_ratio 1
        let m: Vec<f64> = t.iter().map(|t| 1.0 - (-t).exp()).collect();
        let om = oscillation(&m, None, None).unwrap();
        assert_eq!(om.crossings, 1);
        assert!((om.tv_ratio - 1.0).abs() < 1e-12);
    }

    #[test]
    fn decaying_oscillation_has_tv_ratio_of_the_envelope() {
        // y = 1 − e^{−ζωt}cos(ω_d t) with small ζ: total variation ≈ 1 + 2 Σ peaks ≫ 1.
        let t = grid(100.0, 1e-3);
        let y: Vec<f64> = t.iter().map(|&t| second_order(0.05, 1.0, t)).collect();
        let o = oscillation(&y, Some(1.0), Some(0.01)).unwrap();
        // peaks above/below 1 decay by r = exp(−πζ/√(1−ζ²)) per half period; |dev| > 0.01 while r^k > 0.01
        let r = (-PI * 0.05 / (1.0 - 0.0025f64).sqrt()).exp();
        let expect = (0.01f64.ln() / r.ln()).floor() as i64;
        assert!((o.crossings - expect).abs() <= 1, "{} vs {expect}", o.crossings);
        let tv_expect = 1.0 + 2.0 * r / (1.0 - r);
        assert!((o.tv_ratio - tv_expect).abs() < 0.05 * tv_expect, "{} vs {tv_expect}", o.tv_ratio);
    }

    #[test]
    fn bad_options_are_errors() {
        let t = grid(1.0, 0.1);
        let y: Vec<f64> = t.to_vec();
        assert!(step_info(&t, &y, &StepOptions { settling: 0.0, ..Default::default() }).is_err());
        assert!(step_info(&t, &y, &StepOptions { rise: (0.9, 0.1), ..Default::default() }).is_err());
        assert!(step_info(&t, &y, &StepOptions { t_step: Some(2.0), ..Default::default() }).is_err());
        assert!(frac_at_limit(&y, -1.0, 0.0).is_err());
        assert!(mean(&[]).is_err());
        assert!(step_info(&t, &y[1..], &StepOptions::default()).is_err());
    }
}
