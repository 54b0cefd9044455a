//! The fit of the motor-side two-mass model (001 eq. 8) to a measured response.
//!
//! # Model
//! The parameters are those of the `TwoMass` block (components/blocks/src/plant/two_mass.rs):
//! `Jm`, `Jl` (kg·m²), `Ks` (N·m/rad), shaft damping `b`, motor friction `bm`, load friction `bl`
//! (N·m·s/rad). The continuous motor-side response is 001 eq. 8:
//!
//! ```text
//! P1(s) = ωm/τm = (Jl s² + (b + bl) s + Ks) / (a3 s³ + a2 s² + a1 s + a0)
//! a3 = Jm Jl,  a2 = Jl (b + bm) + Jm (b + bl),  a1 = bm (bl + b) + Ks (Jm + Jl) + bl b,  a0 = Ks (bl + bm)
//! ```
//!
//! The record is sampled ([`crate::record`]): the torque is held over each sample (ZOH) and the
//! speed is the encoder's count difference `y_k = (φ_k − φ_{k−1})/Ts`. With the block's state
//! `x = [φm, θ, ωm, ωl]`, `ẋ = A x + B τm` and `[[Ad, Bd], [0, 1]] = exp([[A, B], [0, 0]] Ts)`
//! (exact ZOH, [`torsion_design::expm::expm`]), the model the fit compares with the data is
//!
//! ```text
//! G(e^{iωTs}) = (1 − z⁻¹)/Ts · e₁ᵀ (z I − Ad)⁻¹ Bd,   z = e^{iωTs}
//! ```
//!
//! which tends to `P1(iω)` for `ω Ts → 0` and carries the sampling's lag (about one sample: half
//! from the hold, half from the difference) and its magnitude change near Nyquist exactly.
//! Encoder quantization is not modelled: it is noise on `y`, weighted down through the coherence.
//!
//! # Cost, weights, band
//! Over the bins `ω_m` of the band `[ω_lo, ω_hi]` ([`FitOptions::band`]; default
//! `[max(3 Δω, ω̂_a/3), min(4 ω̂_r, 0.8 π/Ts)]` around the picked resonance `ω̂_r` and
//! antiresonance `ω̂_a`; thinned to at most [`MAX_FIT_BINS`] bins) the fit minimizes
//!
//! ```text
//! C(θ) = Σ_m W_m |ln(G(e^{iω_m Ts}; θ) / G_meas(ω_m))|²,   W_m = γ²_m/(1 − γ²_m),  γ²_m ≤ 0.999
//! ```
//!
//! the squared log-magnitude error plus the squared phase error, each weighted by the inverse
//! variance of the estimate (`var ln G ∝ (1 − γ²)/γ²`, [`crate::spectra`]). The unknowns are
//! `θ = ln(Jm, Jl, Ks, b, bm, bl)` (positive by construction); the friction terms are kept above
//! `1e-9 √(Ks Jl)` of the start (a ξ of 1e-9: negligible) so that a frictionless plant does not
//! run `θ` to −∞ (a term at its floor whose gradient points down is held there for the step).
//! Levenberg–Marquardt on `C` with a forward-difference Jacobian and the normal equations solved
//! by Cholesky (nalgebra), stopped when a step lowers `C` by less than `1e-10 C`, from two starts
//! (`ξ_z = 0.02` and `0.1`); the lower cost wins.
//!
//! # Start
//! [`pick`]: `ω̂_r` is the maximum and `ω̂_a` the minimum below it of `ω |G_meas(ω)|` (which is
//! `1/(Jm+Jl)` at low and `1/Jm` at high frequency), each over coherent bins (`γ² ≥ 0.5`) smoothed
//! by a 5-bin median. Then `r² = (ω̂_r/ω̂_a)²`, `Jm` is the median over coherent bins away from
//! both of `|ω̂_a² − ω²|/(ω |G_meas| |ω̂_r² − ω²|)` (the undamped `P1 = (1/Jm)(s² + ω_a²)/(s (s² + ω_r²))`),
//! `Jl = Jm (r² − 1)`, `Ks = Jl ω̂_a²`, `b = 2 ξ_z √(Ks Jl)`, `bm = bl = 0.01 b`.
//!
//! # Verdict
//! A fit is returned only when it is a two-mass plant the record shows: finite positive
//! parameters, the resonance and antiresonance within a factor 2 of the band, and the two at
//! least [`MIN_PAIR_BINS`] frequency bins apart; otherwise the error says which test failed.
//!
//! # Identifiability
//! `Jm`, `Jl`, `Ks` and `b` shape the band around the resonance and are well determined there.
//! `bm` and `bl` enter mainly through the low-frequency pole `≈ (bm + bl)/(Jm + Jl)` and the
//! numerator's `b + bl`; when that pole lies below the band their estimates are weak (reported,
//! not relied on).

use crate::error::IdentifyError;
use crate::spectra::Frf;
use nalgebra::{Complex, DMatrix, DVector, Matrix4, Vector4};
use serde::{Deserialize, Serialize};

/// The two-mass parameters, named as the `TwoMass` block's (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Motor inertia (kg·m²).
    #[serde(rename = "Jm")]
    pub jm: f64,
    /// Load inertia (kg·m²).
    #[serde(rename = "Jl")]
    pub jl: f64,
    /// Shaft stiffness (N·m/rad).
    #[serde(rename = "Ks")]
    pub ks: f64,
    /// Shaft damping (N·m·s/rad).
    pub b: f64,
    /// Motor-side viscous friction (N·m·s/rad).
    pub bm: f64,
    /// Load-side viscous friction (N·m·s/rad).
    pub bl: f64,
}

impl Params {
    /// The design crate's plant (`Jm`, `Jl`, `Ks`, `b`) for `ω_r`, `ω_a`, `q`, `r`, `ξ_z`.
    pub fn two_mass(&self) -> Result<torsion_design::TwoMass, torsion_design::DesignError> {
        torsion_design::TwoMass::new(self.jm, self.jl, self.ks, self.b)
    }

    /// The continuous `P1(iω)` of 001 eq. 8 (module doc).
    pub fn continuous(&self, w: f64) -> Complex<f64> {
        let Params { jm, jl, ks, b, bm, bl } = *self;
        let s = Complex::new(0.0, w);
        let num = s * s * jl + s * (b + bl) + ks;
        let (a3, a2) = (jm * jl, jl * (b + bm) + jm * (b + bl));
        let (a1, a0) = (bm * (bl + b) + ks * (jm + jl) + bl * b, ks * (bl + bm));
        num / (((s * a3 + a2) * s + a1) * s + a0)
    }

    fn to_theta(self) -> [f64; 6] {
        [self.jm, self.jl, self.ks, self.b, self.bm, self.bl].map(f64::ln)
    }

    fn from_theta(t: &[f64]) -> Params {
        Params { jm: t[0].exp(), jl: t[1].exp(), ks: t[2].exp(), b: t[3].exp(), bm: t[4].exp(), bl: t[5].exp() }
    }
}

/// The sampled model `G(e^{iωTs})` of one parameter set (module doc).
#[derive(Debug, Clone)]
pub struct SampledModel {
    ad: Matrix4<f64>,
    bd: Vector4<f64>,
    ts: f64,
}

impl SampledModel {
    /// Discretize `p` at `ts` (exact ZOH).
    pub fn new(p: &Params, ts: f64) -> Result<SampledModel, IdentifyError> {
        let Params { jm, jl, ks, b, bm, bl } = *p;
        #[rustfmt::skip]
        let m = DMatrix::from_row_slice(5, 5, &[
            0.0, 0.0,      1.0,            0.0,            0.0,
            0.0, 0.0,      1.0,            -1.0,           0.0,
            0.0, -ks / jm, -(b + bm) / jm, b / jm,         1.0 / jm,
            0.0, ks / jl,  b / jl,         -(b + bl) / jl, 0.0,
            0.0, 0.0,      0.0,            0.0,            0.0,
        ]) * ts;
        let e = torsion_design::expm::expm(&m).map_err(|e| IdentifyError::NoConvergence {
            why: format!("the model at Jm = {jm}, Jl = {jl}, Ks = {ks} cannot be discretized: {e}"),
            iterations: 0,
            cost: f64::NAN,
        })?;
        Ok(SampledModel { ad: e.fixed_view::<4, 4>(0, 0).into(), bd: e.fixed_view::<4, 1>(0, 4).into(), ts })
    }

    /// `G(e^{iωTs})` from torque command to count-difference speed.
    pub fn response(&self, w: f64) -> Complex<f64> {
        let z = Complex::from_polar(1.0, w * self.ts);
        let mut m: Matrix4<Complex<f64>> = self.ad.map(|a| Complex::new(-a, 0.0));
        for i in 0..4 {
            m[(i, i)] += z;
        }
        let rhs: Vector4<Complex<f64>> = self.bd.map(|b| Complex::new(b, 0.0));
        let phi = m.lu().solve(&rhs).map_or(Complex::new(f64::NAN, f64::NAN), |x| x[0]);
        (Complex::new(1.0, 0.0) - 1.0 / z) / self.ts * phi
    }
}

/// Options of the fit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FitOptions {
    /// The band `[ω_lo, ω_hi]` (rad/s); default: around the picked resonance (module doc).
    pub band: Option<(f64, f64)>,
}

/// Iterations of one Levenberg–Marquardt run at most.
pub const MAX_ITERATIONS: usize = 300;
/// Coherence cap of the weights (`W ≤ 999`).
pub const MAX_COHERENCE: f64 = 0.999;
/// Coherence of a bin that counts as measured (picking, start values).
pub const MIN_COHERENCE: f64 = 0.5;
/// Mean coherence in the band below which the record has no excitation there.
pub const MIN_BAND_COHERENCE: f64 = 0.3;
/// Fewest bins in the band.
pub const MIN_BINS: usize = 20;
/// Fewest frequency bins between the fitted antiresonance and resonance: a pair closer than this
/// is not resolved by the measurement (a rigid body fits as a two-mass plant with a vanishing load
/// whose pole and zero nearly cancel) and is refused.
pub const MIN_PAIR_BINS: f64 = 2.0;
/// Most bins the fit uses: a band with more is thinned to every `⌈n/MAX_FIT_BINS⌉`-th bin (bounds
/// the time of a fit; 4000 bins take about a second).
pub const MAX_FIT_BINS: usize = 4000;

/// A fitted model.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The fitted parameters.
    pub params: Params,
    /// The start of the winning run.
    pub start: Params,
    /// The picked resonance `ω̂_r` (rad/s).
    pub picked_wr: f64,
    /// The picked antiresonance `ω̂_a` (rad/s).
    pub picked_wa: f64,
    /// The band (rad/s).
    pub band: (f64, f64),
    /// Bins in the band.
    pub points: usize,
    /// The final cost `C` (module doc).
    pub cost: f64,
    /// Weighted RMS of `|ln(G/G_meas)|`: `√(C/Σ W_m)` (about the relative error).
    pub residual: f64,
    /// Mean coherence over the band.
    pub coherence: f64,
    /// Levenberg–Marquardt iterations of the winning run.
    pub iterations: usize,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// Pick `(ω̂_r, ω̂_a)` from the measured response within `[lo, hi]` rad/s (module doc).
pub fn pick(frf: &Frf, lo: f64, hi: f64) -> Result<(f64, f64), IdentifyError> {
    let idx: Vec<usize> = (0..frf.w.len())
        .filter(|&m| frf.w[m] >= lo && frf.w[m] <= hi && frf.coherence[m] >= MIN_COHERENCE && frf.g[m].is_finite())
        .collect();
    let no = |why: String| IdentifyError::NoResonance { lo, hi, why };
    if idx.len() < MIN_BINS {
        return Err(no(format!("{} coherent bins (γ² ≥ {MIN_COHERENCE}), at least {MIN_BINS} are needed", idx.len())));
    }
    let raw: Vec<f64> = idx.iter().map(|&m| frf.w[m] * frf.g[m].norm()).collect();
    let smooth: Vec<f64> = (0..raw.len())
        .map(|i| median(raw[i.saturating_sub(2)..(i + 3).min(raw.len())].to_vec()).unwrap_or(raw[i]))
        .collect();
    let ir = (0..smooth.len()).max_by(|&a, &b| smooth[a].total_cmp(&smooth[b])).unwrap_or(0);
    if ir == 0 {
        return Err(no("ω|G| has its maximum at the lowest coherent bin: no resonance in the range".into()));
    }
    let ia = (0..ir).min_by(|&a, &b| smooth[a].total_cmp(&smooth[b])).unwrap_or(0);
    if ia == 0 || smooth[ia] >= smooth[0] {
        return Err(no(format!(
            "no antiresonance dip of ω|G| below the resonance at {} rad/s",
            torsion_core::fmt_num(frf.w[idx[ir]])
        )));
    }
    Ok((frf.w[idx[ir]], frf.w[idx[ia]]))
}

/// The start values from the picks (module doc).
fn start(frf: &Frf, bins: &[usize], wr: f64, wa: f64, xi_z: f64) -> Option<Params> {
    let jm = median(
        bins.iter()
            .filter(|&&m| frf.coherence[m] >= MIN_COHERENCE)
            .map(|&m| (frf.w[m], frf.g[m].norm()))
            .filter(|(w, _)| (w / wa - 1.0).abs() > 0.2 && (w / wr - 1.0).abs() > 0.2)
            .map(|(w, g)| (wa * wa - w * w).abs() / (w * g * (wr * wr - w * w).abs()))
            .collect(),
    )?;
    let jl = jm * ((wr / wa).powi(2) - 1.0);
    let ks = jl * wa * wa;
    let b = 2.0 * xi_z * (ks * jl).sqrt();
    Some(Params { jm, jl, ks, b, bm: 0.01 * b, bl: 0.01 * b })
}

struct Problem<'a> {
    frf: &'a Frf,
    bins: &'a [usize],
    sqrt_w: Vec<f64>,
    floor: [f64; 6],
}

impl Problem<'_> {
    fn residuals(&self, theta: &[f64]) -> Option<DVector<f64>> {
        let model = SampledModel::new(&Params::from_theta(theta), self.frf.ts).ok()?;
        let mut r = DVector::zeros(2 * self.bins.len());
        for (i, &m) in self.bins.iter().enumerate() {
            let l = (model.response(self.frf.w[m]) / self.frf.g[m]).ln();
            r[2 * i] = self.sqrt_w[i] * l.re;
            r[2 * i + 1] = self.sqrt_w[i] * l.im;
        }
        r.iter().all(|x| x.is_finite()).then_some(r)
    }

    fn clamp(&self, theta: &mut [f64]) {
        for (t, f) in theta.iter_mut().zip(&self.floor) {
            *t = t.max(*f);
        }
    }

    /// Levenberg–Marquardt from `p0`: `(θ, cost, iterations)`.
    fn solve(&self, p0: &Params) -> Result<([f64; 6], f64, usize), IdentifyError> {
        let mut theta = p0.to_theta();
        self.clamp(&mut theta);
        let fail = |why: &str, it, cost| IdentifyError::NoConvergence { why: why.into(), iterations: it, cost };
        let mut r = self.residuals(&theta).ok_or_else(|| fail("the start model is not finite", 0, f64::NAN))?;
        let mut cost = r.norm_squared();
        let mut lambda = 1e-3;
        for it in 1..=MAX_ITERATIONS {
            let mut jac = DMatrix::zeros(r.len(), 6);
            for j in 0..6 {
                let mut t = theta;
                let h = 1e-6 * theta[j].abs().max(1.0);
                t[j] += h;
                let rj =
                    self.residuals(&t).ok_or_else(|| fail("the model is not finite near the iterate", it, cost))?;
                jac.set_column(j, &((rj - &r) / h));
            }
            let mut a = jac.transpose() * &jac;
            let mut g = jac.transpose() * &r;
            // active set: a friction term at its floor that the gradient pushes down stays there
            for j in 0..6 {
                if theta[j] <= self.floor[j] && g[j] > 0.0 {
                    a.set_row(j, &nalgebra::RowDVector::zeros(6));
                    a.set_column(j, &DVector::zeros(6));
                    a[(j, j)] = 1.0;
                    g[j] = 0.0;
                }
            }
            let mut improved = false;
            for _ in 0..30 {
                let mut m = a.clone();
                for i in 0..6 {
                    m[(i, i)] += lambda * a[(i, i)].max(1e-12);
                }
                let Some(ch) = m.cholesky() else {
                    lambda *= 10.0;
                    continue;
                };
                let step = ch.solve(&(-&g));
                let mut t = theta;
                for j in 0..6 {
                    t[j] += step[j];
                }
                self.clamp(&mut t);
                match self.residuals(&t) {
                    Some(rt) if rt.norm_squared() < cost => {
                        let new = rt.norm_squared();
                        let moved = (0..6).map(|j| (t[j] - theta[j]).abs()).fold(0.0, f64::max);
                        let done = cost - new <= 1e-10 * cost || moved < 1e-10;
                        (theta, r, cost) = (t, rt, new);
                        lambda = (lambda / 3.0).max(1e-12);
                        if done {
                            return Ok((theta, cost, it));
                        }
                        improved = true;
                        break;
                    }
                    _ => lambda *= 4.0,
                }
            }
            if !improved {
                // no step lowers the cost: a minimum up to the finite-difference accuracy
                return Ok((theta, cost, it));
            }
        }
        Err(fail("the iteration limit was reached", MAX_ITERATIONS, cost))
    }
}

/// The default band around the picks (module doc).
pub fn default_band(frf: &Frf, wr: f64, wa: f64) -> (f64, f64) {
    let dw = frf.w[0];
    ((3.0 * dw).max(wa / 3.0), (4.0 * wr).min(0.8 * std::f64::consts::PI / frf.ts))
}

/// Fit the sampled two-mass model to `frf` (module doc).
pub fn fit(frf: &Frf, opts: &FitOptions) -> Result<Fit, IdentifyError> {
    let nyq = std::f64::consts::PI / frf.ts;
    let dw = frf.w[0];
    if let Some((lo, hi)) = opts.band {
        if !(lo.is_finite() && lo > 0.0) {
            return Err(IdentifyError::BadOption { name: "band start", value: lo, allowed: "finite and > 0 rad/s" });
        }
        if !(hi.is_finite() && hi > lo && hi < nyq) {
            return Err(IdentifyError::BadOption {
                name: "band end",
                value: hi,
                allowed: "greater than the band start and below the Nyquist frequency π/Ts",
            });
        }
        if lo < 3.0 * dw {
            return Err(IdentifyError::TooShort {
                what: format!(
                    "the band starts at {} rad/s, below 3 Δω = {} rad/s of the {}-sample segments; \
                     segments of at least {} s (a record of at least {} s) resolve it",
                    torsion_core::fmt_num(lo),
                    torsion_core::fmt_num(3.0 * dw),
                    frf.nfft,
                    torsion_core::fmt_num(6.0 * std::f64::consts::PI / lo),
                    torsion_core::fmt_num(6.0 * std::f64::consts::PI / lo * 4.5),
                ),
            });
        }
    }
    let (search_lo, search_hi) = opts.band.unwrap_or((3.0 * dw, 0.8 * nyq));
    let in_search: Vec<usize> = (0..frf.w.len()).filter(|&m| frf.w[m] >= search_lo && frf.w[m] <= search_hi).collect();
    check_excitation(frf, &in_search, search_lo, search_hi)?;
    let (wr, wa) = pick(frf, search_lo, search_hi)?;
    let band = opts.band.unwrap_or_else(|| default_band(frf, wr, wa));
    let bins: Vec<usize> =
        (0..frf.w.len()).filter(|&m| frf.w[m] >= band.0 && frf.w[m] <= band.1 && frf.g[m].is_finite()).collect();
    if bins.len() < MIN_BINS {
        return Err(IdentifyError::TooShort {
            what: format!(
                "{} frequency bins in the band {}–{} rad/s, at least {MIN_BINS} are needed (a longer record or a wider band)",
                bins.len(),
                torsion_core::fmt_num(band.0),
                torsion_core::fmt_num(band.1)
            ),
        });
    }
    check_excitation(frf, &bins, band.0, band.1)?;
    let thin = bins.len().div_ceil(MAX_FIT_BINS);
    let bins: Vec<usize> = bins.into_iter().step_by(thin).collect();
    let weights: Vec<f64> = bins
        .iter()
        .map(|&m| {
            let c = frf.coherence[m].min(MAX_COHERENCE);
            c / (1.0 - c)
        })
        .collect();
    let mut best: Option<(Params, [f64; 6], f64, usize)> = None;
    let mut last_err = None;
    for xi_z in [0.02, 0.1] {
        let Some(p0) = start(frf, &bins, wr, wa, xi_z) else {
            continue;
        };
        let fl = (1e-9 * (p0.ks * p0.jl).sqrt()).ln();
        let problem = Problem {
            frf,
            bins: &bins,
            sqrt_w: weights.iter().map(|w| w.sqrt()).collect(),
            floor: [f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY, fl, fl, fl],
        };
        match problem.solve(&p0) {
            Ok((theta, cost, it)) if best.as_ref().is_none_or(|b| cost < b.2) => best = Some((p0, theta, cost, it)),
            Ok(_) => {}
            Err(e) => last_err = Some(e),
        }
    }
    let Some((p0, theta, cost, iterations)) = best else {
        return Err(last_err.unwrap_or(IdentifyError::NoConvergence {
            why: "no start values: no coherent bins away from the picked resonance and antiresonance".into(),
            iterations: 0,
            cost: f64::NAN,
        }));
    };
    let params = Params::from_theta(&theta);
    let p = [params.jm, params.jl, params.ks, params.b, params.bm, params.bl];
    if !p.iter().all(|x| x.is_finite() && *x > 0.0) {
        return Err(IdentifyError::NoConvergence {
            why: format!("non-finite parameters {params:?}"),
            iterations,
            cost,
        });
    }
    let tm = params.two_mass().map_err(|e| IdentifyError::NoConvergence { why: e.to_string(), iterations, cost })?;
    for (name, w) in [("resonance", tm.wr()), ("antiresonance", tm.wa())] {
        if !(band.0 / 2.0..=band.1 * 2.0).contains(&w) {
            return Err(IdentifyError::NoConvergence {
                why: format!(
                    "the fitted {name} {} rad/s lies outside the band {}–{} rad/s",
                    torsion_core::fmt_num(w),
                    torsion_core::fmt_num(band.0),
                    torsion_core::fmt_num(band.1)
                ),
                iterations,
                cost,
            });
        }
    }
    if tm.wr() - tm.wa() < MIN_PAIR_BINS * dw {
        return Err(IdentifyError::NoResonance {
            lo: band.0,
            hi: band.1,
            why: format!(
                "the fitted antiresonance {} and resonance {} rad/s are {} rad/s apart, less than {MIN_PAIR_BINS} \
                 frequency bins of {} rad/s: the record shows no resolved two-mass mode (a rigid load, or a mode \
                 the resolution cannot separate: longer segments, --nfft, resolve it)",
                torsion_core::fmt_num(tm.wa()),
                torsion_core::fmt_num(tm.wr()),
                torsion_core::fmt_num(tm.wr() - tm.wa()),
                torsion_core::fmt_num(dw)
            ),
        });
    }
    let wsum: f64 = weights.iter().sum();
    let coherence = bins.iter().map(|&m| frf.coherence[m]).sum::<f64>() / bins.len() as f64;
    Ok(Fit {
        params,
        start: p0,
        picked_wr: wr,
        picked_wa: wa,
        band,
        points: bins.len(),
        cost,
        residual: (cost / wsum).sqrt(),
        coherence,
        iterations,
    })
}

fn check_excitation(frf: &Frf, bins: &[usize], lo: f64, hi: f64) -> Result<(), IdentifyError> {
    let power: f64 = bins.iter().map(|&m| frf.input_power[m]).sum();
    let total: f64 = frf.input_power.iter().sum();
    if bins.is_empty() || !(power > 1e-12 * total && power > 0.0) {
        return Err(IdentifyError::NoExcitation {
            lo,
            hi,
            what: if total > 0.0 {
                format!("the excitation has no power there ({} of its total)", torsion_core::fmt_num(power / total))
            } else {
                "the excitation is constant".into()
            },
        });
    }
    let mean = bins.iter().map(|&m| frf.coherence[m]).sum::<f64>() / bins.len() as f64;
    if mean < MIN_BAND_COHERENCE {
        return Err(IdentifyError::NoExcitation {
            lo,
            hi,
            what: format!(
                "the mean coherence is {}, at least {MIN_BAND_COHERENCE} is needed (a larger excitation amplitude or a longer record)",
                torsion_core::fmt_num(mean)
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_model_tends_to_eq8_and_lags_one_sample() {
        let p = Params { jm: 0.01, jl: 0.03, ks: 300.0, b: 0.05, bm: 0.002, bl: 0.001 };
        let ts = 1e-4;
        let m = SampledModel::new(&p, ts).unwrap();
        for w in [10.0, 100.0, 250.0, 1000.0] {
            let g = m.response(w);
            // hold and difference each delay by Ts/2: G ≈ P1(iω) e^{−iωTs} for ωTs ≪ 1
            let want = p.continuous(w) * Complex::from_polar(1.0, -w * ts);
            assert!((g / want - 1.0).norm() < 2.0 * (w * ts).powi(2), "ω = {w}: {g} vs {want}");
        }
    }

    #[test]
    fn continuous_response_is_eq8_with_the_design_crates_p1_for_no_friction() {
        let p = Params { jm: 0.02, jl: 0.1, ks: 50.0, b: 0.03, bm: 0.0, bl: 0.0 };
        let p1 = p.two_mass().unwrap().p1();
        for w in [1.0, 22.0, 54.0, 300.0] {
            let (a, b) = (p.continuous(w), p1.freq(w));
            assert!((a / b - 1.0).norm() < 1e-12, "{a} vs {b}");
        }
    }
}
