//! The metrics of a study: [`Metric`] (step-response fields and window statistics), the
//! `alias.metric` columns ([`MetricSpec`]) and their options ([`MetricOptions`]).

use super::{MetricProblem, StudyError};
use crate::metrics::StepOptions;

/// Field of [`crate::metrics::StepInfo`] used as a metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepField {
    /// `overshoot`: `100·max(0, max z − 1)`, % of the step.
    Overshoot,
    /// `undershoot`: `100·max(0, −min z)`, % of the step.
    Undershoot,
    /// `settling_time`: from `t_step` until `y` stays within the settling band (s).
    SettlingTime,
    /// `rise_time`: from `z = r_lo` to `z = r_hi` (s).
    RiseTime,
    /// `peak`: `y` at the maximum of `z`.
    Peak,
    /// `peak_time`: time of the peak from `t_step` (s).
    PeakTime,
    /// `steady_state`: the last sample.
    SteadyState,
    /// `settling_min`: minimum of `y` from the `r_hi` crossing on.
    SettlingMin,
    /// `settling_max`: maximum of `y` from the `r_hi` crossing on.
    SettlingMax,
    /// `ss_error`: `y_final − steady_state` (0 without `y_final`).
    SsError,
    /// `settled`: 1 when the last sample is inside the settling band, else 0.
    Settled,
}

/// A per-run metric of one alias.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// A `step_info` field (python-control's definitions, [`crate::metrics`]).
    Step(StepField),
    /// `mean`: sample mean over the window of [`MetricOptions::window`] (default the whole
    /// run), like every window statistic below.
    Mean,
    /// `rms`: root mean square `√(Σ y²/N)` over the window.
    Rms,
    /// `std`: population standard deviation `√(Σ (y − ȳ)²/N)` over the window.
    Std,
    /// `peak_to_peak`: `max − min` over the window.
    PeakToPeak,
    /// `min`: smallest sample in the window.
    Min,
    /// `max`: largest sample in the window.
    Max,
    /// `max_abs`: largest `|y|` in the window.
    MaxAbs,
    /// Fraction of samples in the window with `|y| ≥ limit − tol`.
    FracAtLimit,
    /// `final`: the last sample of the run (not windowed).
    Final,
    /// 1 when `|y|` exceeded [`MetricOptions::bound`] or the run stopped on a non-finite value, else 0.
    Diverged,
}

/// Every metric name with its meaning, in documentation order.
pub const METRICS: &[(&str, Metric)] = &[
    ("overshoot", Metric::Step(StepField::Overshoot)),
    ("undershoot", Metric::Step(StepField::Undershoot)),
    ("settling_time", Metric::Step(StepField::SettlingTime)),
    ("rise_time", Metric::Step(StepField::RiseTime)),
    ("peak", Metric::Step(StepField::Peak)),
    ("peak_time", Metric::Step(StepField::PeakTime)),
    ("steady_state", Metric::Step(StepField::SteadyState)),
    ("settling_min", Metric::Step(StepField::SettlingMin)),
    ("settling_max", Metric::Step(StepField::SettlingMax)),
    ("ss_error", Metric::Step(StepField::SsError)),
    ("settled", Metric::Step(StepField::Settled)),
    ("mean", Metric::Mean),
    ("rms", Metric::Rms),
    ("std", Metric::Std),
    ("peak_to_peak", Metric::PeakToPeak),
    ("min", Metric::Min),
    ("max", Metric::Max),
    ("max_abs", Metric::MaxAbs),
    ("frac_at_limit", Metric::FracAtLimit),
    ("final", Metric::Final),
    ("diverged", Metric::Diverged),
];

impl Metric {
    /// The metric called `name` (error: the known names).
    pub fn parse(alias: &str, name: &str) -> Result<Metric, StudyError> {
        METRICS.iter().find(|(n, _)| *n == name).map(|(_, m)| *m).ok_or_else(|| StudyError::Metric {
            alias: alias.into(),
            metric: name.into(),
            why: MetricProblem::Unknown { known: METRICS.iter().map(|(n, _)| *n).collect() },
        })
    }
    /// The metric's name in [`METRICS`], e.g. `settling_time`.
    pub fn name(&self) -> &'static str {
        METRICS.iter().find(|(_, m)| m == self).map_or("?", |(n, _)| n)
    }
}

/// One metric column: `alias.metric`.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricSpec {
    /// A recorded alias of the description.
    pub alias: String,
    /// The metric of its samples.
    pub metric: Metric,
}

/// Options of the metrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricOptions {
    /// Options of `step_info` (t_step, y0, final, settling band, rise limits).
    pub step: StepOptions,
    /// Window `[t0, t1]` (s) of the window statistics; `None`: the whole run.
    pub window: Option<(f64, f64)>,
    /// Limit of `frac_at_limit` (> 0).
    pub limit: Option<f64>,
    /// Tolerance of `frac_at_limit`, `0 ≤ tol < limit` ([`Default`]: 0; the script API's
    /// default is `1e-9·limit`).
    pub tol: f64,
    /// Bound of `diverged` (default `+∞`: only non-finite values count).
    pub bound: f64,
}

impl Default for MetricOptions {
    fn default() -> Self {
        MetricOptions { step: StepOptions::default(), window: None, limit: None, tol: 0.0, bound: f64::INFINITY }
    }
}

impl MetricOptions {
    pub(super) fn text(&self) -> String {
        format!("{:?}", self)
    }
}
