//! The identification result as written to `plant.json` (the layout of issue 20):
//!
//! ```text
//! {"kind": "TwoMass",
//!  "params": {"Jm", "Jl", "Ks", "b", "bm", "bl"},          SI, the TwoMass block's names
//!  "wr", "wa", "q", "r", "xi_z",                           rad/s, rad/s, 1, 1, 1 (torsion-design)
//!  "fit": {"band": [lo, hi] (rad/s), "residual", "coherence", "points", "iterations", "cost",
//!          "estimator": "H1" | "S_ey/S_eu", "window": "Hann", "overlap", "nfft", "segments",
//!          "ts" (s), "picked": {"wr", "wa"} (rad/s)},
//!  "uncertainty": {"w": [...] (rad/s), "delta": [...]}}
//! ```
//!
//! `wr = √(Ks (1/Jm + 1/Jl))`, `wa = √(Ks/Jl)`, `q = Jm/(Jm + Jl)`, `r = wr/wa`,
//! `xi_z = b/(2√(Ks Jl))` are those of [`torsion_design::TwoMass`] (000 eqs. 2–5, 001 eqs. 4–5);
//! they use `b` and ignore `bm`, `bl`.

use crate::fit::{Fit, Params};
use crate::spectra::Estimator;
use crate::uncertainty::Uncertainty;
use serde::{Deserialize, Serialize};

/// The resonance and antiresonance picked from the measured response (the fit's start).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Picked {
    /// Picked resonance (rad/s).
    pub wr: f64,
    /// Picked antiresonance (rad/s).
    pub wa: f64,
}

/// How the fit was made and how well it matches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitSummary {
    /// The fitted band `[ω_lo, ω_hi]` (rad/s).
    pub band: [f64; 2],
    /// Weighted RMS of the log error (about the relative error of the fit, [`Fit::residual`]).
    pub residual: f64,
    /// Mean coherence over the band.
    pub coherence: f64,
    /// Frequency bins in the band.
    pub points: usize,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// The weighted cost reached.
    pub cost: f64,
    /// The frequency-response estimator.
    pub estimator: Estimator,
    /// The Welch window.
    pub window: String,
    /// The Welch overlap (fraction).
    pub overlap: f64,
    /// Welch segment length (samples).
    pub nfft: usize,
    /// Segments averaged.
    pub segments: usize,
    /// Sample time of the record (s).
    pub ts: f64,
    /// The picked resonance and antiresonance.
    pub picked: Picked,
}

/// The content of `plant.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantFile {
    /// Always `TwoMass`.
    pub kind: String,
    /// The fitted parameters.
    pub params: Params,
    /// Undamped resonance (rad/s).
    pub wr: f64,
    /// Antiresonance (rad/s).
    pub wa: f64,
    /// Inertia ratio `Jm/(Jm+Jl)`.
    pub q: f64,
    /// Resonance ratio `wr/wa`.
    pub r: f64,
    /// Antiresonance damping.
    pub xi_z: f64,
    /// The fit.
    pub fit: FitSummary,
    /// The uncertainty bound.
    pub uncertainty: Uncertainty,
}

impl PlantFile {
    /// Pretty-printed JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// From a fit and its summary inputs; `None` if the fitted plant is not a valid two-mass plant.
    pub(crate) fn new(fit: &Fit, summary: FitSummary, uncertainty: Uncertainty) -> Option<PlantFile> {
        let tm = fit.params.two_mass().ok()?;
        Some(PlantFile {
            kind: "TwoMass".into(),
            params: fit.params,
            wr: tm.wr(),
            wa: tm.wa(),
            q: tm.q(),
            r: tm.r(),
            xi_z: tm.xi_z(),
            fit: summary,
            uncertainty,
        })
    }

    /// The short table printed by `torsion identify`.
    pub fn table(&self) -> String {
        use torsion_core::fmt_num as f;
        let p = &self.params;
        let mut s = String::new();
        let rows: [(&str, f64, &str); 11] = [
            ("Jm", p.jm, "kg.m2"),
            ("Jl", p.jl, "kg.m2"),
            ("Ks", p.ks, "N.m/rad"),
            ("b", p.b, "N.m.s/rad"),
            ("bm", p.bm, "N.m.s/rad"),
            ("bl", p.bl, "N.m.s/rad"),
            ("wr", self.wr, "rad/s"),
            ("wa", self.wa, "rad/s"),
            ("q", self.q, ""),
            ("r", self.r, ""),
            ("xi_z", self.xi_z, ""),
        ];
        for (name, v, unit) in rows {
            s += &format!("{name:<6}{:>14}  {unit}\n", f(v));
        }
        let fit = &self.fit;
        s += &format!(
            "fit: {} over {}–{} rad/s ({} bins, {} segments of {}), coherence {}, residual {}, {} iterations\n",
            match fit.estimator {
                Estimator::H1 => "H1",
                Estimator::ClosedLoop => "S_ey/S_eu",
            },
            f(fit.band[0]),
            f(fit.band[1]),
            fit.points,
            fit.segments,
            fit.nfft,
            f(fit.coherence),
            f(fit.residual),
            fit.iterations
        );
        s
    }
}
