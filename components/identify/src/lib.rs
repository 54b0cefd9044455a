//! # torsion-identify — the two-mass plant from a measured record
//!
//! A drive record (torque command, encoder speed, and for a closed-loop experiment the excitation
//! added to the torque) becomes the motor-side two-mass model of 001 eq. 8 with its
//! multiplicative uncertainty (001 eqs. 23–24), one module per step:
//!
//! - [`record`]: CSV reading and the uniform-sampling check;
//! - [`spectra`]: Welch-averaged H1 with coherence, and the closed-loop estimate `S_ey/S_eu`;
//! - [`fit`]: the sampled (ZOH, count-difference speed) two-mass model fitted by Levenberg–Marquardt
//!   from the picked resonance and antiresonance;
//! - [`uncertainty`]: `|δ(iω)| = |G_meas/G_model − 1|` as a smoothed upper bound on a grid;
//! - [`result`]: the `plant.json` layout ([`PlantFile`]).
//!
//! [`identify`] runs them in order. Method, equations, assumptions, limits and the measured
//! accuracy: `docs/commissioning.md`.
#![forbid(unsafe_code)]

pub mod error;
pub mod fit;
pub mod record;
pub mod result;
pub mod spectra;
pub mod uncertainty;

pub use error::IdentifyError;
pub use fit::{Fit, FitOptions, Params, SampledModel};
pub use record::{Columns, Record};
pub use result::{FitSummary, Picked, PlantFile};
pub use spectra::{Estimator, Frf, Welch};
pub use uncertainty::Uncertainty;

pub use nalgebra::Complex;

/// Options of [`identify`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Options {
    /// Welch segment length (default [`Welch::for_len`]).
    pub nfft: Option<usize>,
    /// The fitted band (rad/s); default around the picked resonance ([`fit::default_band`]).
    pub band: Option<(f64, f64)>,
    /// When to give up ([`IdentifyError::TimeLimit`]): looked at before every Welch segment, the
    /// only work that grows with the record (the fit is bounded: at most
    /// [`fit::MAX_ITERATIONS`] iterations over at most `MAX_FIT_BINS` bins, from two starts).
    pub deadline: Option<std::time::Instant>,
}

/// Everything an identification produced: the file content and the curves of `frf.svg`.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The content of `plant.json`.
    pub plant: PlantFile,
    /// The measured response.
    pub frf: Frf,
    /// The fitted sampled model on the measured bins.
    pub model: Vec<Complex<f64>>,
    /// The fit.
    pub fit: Fit,
}

/// Identify the two-mass plant from `record` (open loop when it has no excitation).
pub fn identify(record: &Record, opts: &Options) -> Result<Identification, IdentifyError> {
    let welch = Welch { nfft: opts.nfft.unwrap_or_else(|| Welch::for_len(record.len()).nfft) };
    let frf = match &record.e {
        None => spectra::h1_until(&record.u, &record.y, record.ts, &welch, opts.deadline)?,
        Some(e) => spectra::closed_loop_until(e, &record.u, &record.y, record.ts, &welch, opts.deadline)?,
    };
    let fit = fit::fit(&frf, &FitOptions { band: opts.band })?;
    let sampled = SampledModel::new(&fit.params, record.ts)?;
    let model = frf.w.iter().map(|&w| sampled.response(w)).collect();
    let summary = FitSummary {
        band: [fit.band.0, fit.band.1],
        residual: fit.residual,
        coherence: fit.coherence,
        points: fit.points,
        iterations: fit.iterations,
        cost: fit.cost,
        estimator: frf.estimator,
        window: "Hann".into(),
        overlap: Welch::OVERLAP,
        nfft: frf.nfft,
        segments: frf.segments,
        ts: record.ts,
        picked: Picked { wr: fit.picked_wr, wa: fit.picked_wa },
    };
    let unc = uncertainty::bound(&frf, &fit.params);
    let plant = PlantFile::new(&fit, summary, unc).ok_or_else(|| IdentifyError::NoConvergence {
        why: format!("the fitted parameters {:?} are not a valid two-mass plant", fit.params),
        iterations: fit.iterations,
        cost: fit.cost,
    })?;
    Ok(Identification { plant, frf, model, fit })
}
