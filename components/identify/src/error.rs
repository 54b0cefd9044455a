//! Errors of the identification. Every variant carries the offending facts; numbers in the
//! messages go through [`torsion_core::Num`].

use torsion_core::Num;

/// An error reading a record, estimating its spectra or fitting the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentifyError {
    /// The deadline of [`crate::Options::deadline`] passed while the spectra were averaged.
    #[error("the time limit was reached while averaging the spectra, after {done} of {segments} Welch segments")]
    TimeLimit {
        /// Segments averaged when it stopped.
        done: usize,
        /// Segments of the record.
        segments: usize,
    },
    /// The CSV file could not be read or parsed.
    #[error("{file}: {message}")]
    Csv {
        /// The file.
        file: String,
        /// What went wrong (with the line where known).
        message: String,
    },
    /// A column asked for is not in the header.
    #[error("{file}: no column '{column}' (for {role}); the header has: {header}")]
    NoColumn {
        /// The file.
        file: String,
        /// The column name asked for.
        column: String,
        /// What it was asked for: `--input`, `--output`, `--time`, `--excitation`.
        role: &'static str,
        /// The columns of the header, comma-separated.
        header: String,
    },
    /// A value that is not a finite number.
    #[error("{origin}: column '{column}', row {row}: value {value} is not a finite number")]
    NotFinite {
        /// The file, or `record` for data handed over in memory.
        origin: String,
        /// The column (or series) name.
        column: String,
        /// 1-based data row (the CSV line is `row + 1` with the header).
        row: usize,
        /// The text or value found.
        value: String,
    },
    /// The series of a record have different lengths.
    #[error(
        "record: series '{column}' has {len} samples, the time has {expected}; all series need one value per time"
    )]
    LengthMismatch {
        /// The series.
        column: String,
        /// Its length.
        len: usize,
        /// The length of the time series.
        expected: usize,
    },
    /// Time does not increase strictly.
    #[error("{origin}: time is not increasing at row {row}: t = {} s follows t = {} s", Num(*t), Num(*t_prev))]
    NotMonotonic {
        /// The file, or `record`.
        origin: String,
        /// 1-based data row of the offending time.
        row: usize,
        /// The time there (s).
        t: f64,
        /// The time of the row before (s).
        t_prev: f64,
    },
    /// Sampling is not uniform.
    #[error(
        "{origin}: sampling is not uniform at row {row}: step {} s, the mean step is {} s; allowed deviation {} of the step",
        Num(*step), Num(*ts), Num(*tolerance)
    )]
    NonUniform {
        /// The file, or `record`.
        origin: String,
        /// 1-based data row ending the offending step.
        row: usize,
        /// That step (s).
        step: f64,
        /// The mean step `(t_last − t_first)/(n − 1)` (s).
        ts: f64,
        /// The allowed relative deviation.
        tolerance: f64,
    },
    /// The record is too short for the estimate asked for.
    #[error("record too short: {what}")]
    TooShort {
        /// What needs more samples (with the numbers).
        what: String,
    },
    /// An option is out of its range.
    #[error("option {name} = {} is out of range; allowed: {allowed}", Num(*value))]
    BadOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The excitation does not reach the output in the band (coherence too low, or no input power).
    #[error(
        "no excitation in the band {}–{} rad/s: {what}",
        Num(*lo), Num(*hi)
    )]
    NoExcitation {
        /// Band start (rad/s).
        lo: f64,
        /// Band end (rad/s).
        hi: f64,
        /// What was found (mean coherence, input power).
        what: String,
    },
    /// No resonance / antiresonance pair could be picked from the measured response.
    #[error("no resonance and antiresonance found in {}–{} rad/s: {why}", Num(*lo), Num(*hi))]
    NoResonance {
        /// Search start (rad/s).
        lo: f64,
        /// Search end (rad/s).
        hi: f64,
        /// Why not.
        why: String,
    },
    /// The least-squares fit did not converge or converged to an invalid plant.
    #[error("the two-mass fit did not converge: {why} (after {iterations} iterations, cost {})", Num(*cost))]
    NoConvergence {
        /// Why.
        why: String,
        /// Iterations done.
        iterations: usize,
        /// The weighted cost reached.
        cost: f64,
    },
}
