//! Studies: parameter sweeps and Monte Carlo over any [`SystemDesc`], in parallel
//! (rayon), shardable over the machines of a cluster array job.
//!
//! ```text
//!   Study { desc, t_end, plan: Grid | MonteCarlo, metrics, options }
//!     row i ──► desc with the row's parameter values (SystemDesc::set_param)
//!           ──► build, run 0 → t_end with a MetricsObserver (no recording), terminate
//!           ──► Row { run: i, parameter values, metric values | error text }
//!   rows of this shard (i mod N = K), over the threads ──► Table (row order = run index)
//! ```
//!
//! - **Grid** ([`Plan::Grid`]): full factorial over the paths in the order given, the
//!   last path varying fastest (nested loops); `zip`: the i-th values of every path
//!   together (all arrays the same length).
//! - **Monte Carlo** ([`Plan::MonteCarlo`]): `n` rows, row `i` drawn from the generator
//!   of `(seed, i)` ([`dist`]): the table does not depend on threads or shards.
//! - **Metrics** ([`MetricSpec`]): `alias.metric` columns over recorded aliases of the
//!   description, computed while the run streams ([`observe`]).
//! - A run that fails (bad parameter value, non-finite value, a panic) gives a row with its
//!   error text; the study goes on.
//! - **Sharding** ([`Shard`]): shard `K` of `N` runs the rows `i` with `i mod N = K`;
//!   its table and a `*.shard.json` sidecar (the study's fingerprint, `K`, `N`) are merged
//!   by [`merge`] into exactly the CSV an unsharded run writes.
//!
//! Bounds: at most [`MAX_RUNS`] rows and [`MAX_TOTAL_STEPS`] base steps per study,
//! at most [`MAX_THREADS`] threads.

pub mod dist;
pub mod observe;
mod table;

pub use dist::{Dist, SplitMix64};
pub use observe::MetricsObserver;
pub use table::{merge, MergeReport, Row, Table};

use crate::desc::SystemDesc;
use crate::metrics::StepOptions;
use crate::split_path;
use rayon::prelude::*;
use std::fmt::Write as _;
use thiserror::Error;

/// Most rows of one study.
pub const MAX_RUNS: usize = 1_000_000;
/// Most base steps of one study (all rows together).
pub const MAX_TOTAL_STEPS: u64 = 10_000_000_000;
/// Most worker threads.
pub const MAX_THREADS: usize = 256;
/// Default Monte Carlo seed.
pub const DEFAULT_SEED: u64 = 20_240_615;

/// A bad study specification (each names the option, path or value and the rule).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StudyError {
    /// A varied path that is not a settable parameter of the description, or given twice.
    #[error("parameter '{path}': {why}")]
    Path {
        /// The path as given, `instance.variable`.
        path: String,
        /// What is wrong, e.g. `given twice` or the master's error text.
        why: String,
    },
    /// The values of one grid path: empty, non-finite, or a `zip` length mismatch.
    #[error("grid '{path}': {why}")]
    Grid {
        /// The path whose values are wrong.
        path: String,
        /// What is wrong, e.g. `value NaN is not finite`.
        why: String,
    },
    /// A distribution with non-finite or out-of-range parameters, or of unknown kind.
    #[error("distribution of '{path}': {why}")]
    Dist {
        /// The path the distribution is for.
        path: String,
        /// The distribution as given and the rule it breaks.
        why: String,
    },
    /// A metric of an alias that is not recorded, of an unknown name, or without its option.
    #[error("metric '{alias}.{metric}': {why}")]
    Metric {
        /// The recorded alias the metric is asked of.
        alias: String,
        /// The metric name as given.
        metric: String,
        /// What is wrong (with the known names or the recorded aliases).
        why: String,
    },
    /// Any other bad specification (system, `t_end`, bounds, options, threads).
    #[error("{what}")]
    Bad {
        /// The option, the value and the rule, as a sentence.
        what: String,
    },
    /// A shard specification out of range or not of the form `K/N`.
    #[error("shard '{spec}': {why}")]
    Shard {
        /// The shard as given, e.g. `4/4`.
        spec: String,
        /// The rule it breaks.
        why: String,
    },
    /// Shard tables that cannot be merged (missing, of another study, duplicated, unreadable).
    #[error("merge: {what}")]
    Merge {
        /// The file and what is wrong with it.
        what: String,
    },
}

fn bad<T>(what: impl Into<String>) -> Result<T, StudyError> {
    Err(StudyError::Bad { what: what.into() })
}

/// Which rows a study has.
#[derive(Debug, Clone, PartialEq)]
pub enum Plan {
    /// Paths with their values: full factorial, or paired (`zip`).
    Grid {
        /// Parameter paths `instance.variable`, the last varying fastest.
        paths: Vec<String>,
        /// The values of each path, finite and non-empty.
        values: Vec<Vec<f64>>,
        /// Pair the i-th values of every path (all arrays one length) instead of the full factorial.
        zip: bool,
    },
    /// `n` samples of the distributions of `paths`, seeded.
    MonteCarlo {
        /// Parameter paths `instance.variable`, drawn in this order.
        paths: Vec<String>,
        /// One distribution per path.
        dists: Vec<Dist>,
        /// Number of rows, in `[1, MAX_RUNS]`.
        n: usize,
        /// Seed of the generator ([`DEFAULT_SEED`] unless given).
        seed: u64,
    },
}

impl Plan {
    fn paths(&self) -> &[String] {
        match self {
            Plan::Grid { paths, .. } | Plan::MonteCarlo { paths, .. } => paths,
        }
    }
    fn len(&self) -> usize {
        match self {
            Plan::Grid { values, zip: true, .. } => values.first().map_or(0, Vec::len),
            Plan::Grid { values, .. } => values.iter().map(Vec::len).product(),
            Plan::MonteCarlo { n, .. } => *n,
        }
    }
    /// The parameter values of row `i`.
    pub fn row(&self, i: usize) -> Vec<f64> {
        match self {
            Plan::Grid { values, zip: true, .. } => values.iter().map(|v| v[i]).collect(),
            Plan::Grid { values, .. } => {
                let mut r = i;
                let mut out = vec![0.0; values.len()];
                for (j, v) in values.iter().enumerate().rev() {
                    out[j] = v[r % v.len()];
                    r /= v.len();
                }
                out
            }
            Plan::MonteCarlo { dists, seed, .. } => {
                let mut g = SplitMix64::for_row(*seed, i as u64);
                dists.iter().map(|d| d.sample(&mut g)).collect()
            }
        }
    }
    fn text(&self) -> String {
        let mut b = ryu::Buffer::new();
        match self {
            Plan::Grid { paths, values, zip } => {
                let mut s = format!("grid zip={zip}");
                for (p, v) in paths.iter().zip(values) {
                    let _ = write!(s, ";{p}=");
                    for x in v {
                        let _ = write!(s, "{},", b.format(*x));
                    }
                }
                s
            }
            Plan::MonteCarlo { paths, dists, n, seed } => {
                let mut s = format!("mc n={n} seed={seed}");
                for (p, d) in paths.iter().zip(dists) {
                    let _ = write!(s, ";{p}~{}", d.text());
                }
                s
            }
        }
    }
}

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
            why: format!("unknown metric; known: {}", METRICS.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")),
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
    fn text(&self) -> String {
        format!("{:?}", self)
    }
}

/// Shard `index` of `count` (0-based: `0 ≤ index < count`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `K`: this shard runs the rows `i` with `i mod count = index`.
    pub index: usize,
    /// `N`: number of shards, in `[1, Shard::MAX]`.
    pub count: usize,
}

impl Shard {
    /// Most shards of a study.
    pub const MAX: usize = 100_000;

    /// A checked shard.
    pub fn new(index: usize, count: usize, spec: &str) -> Result<Shard, StudyError> {
        let e = |why: String| Err(StudyError::Shard { spec: spec.into(), why });
        if count == 0 || count > Shard::MAX {
            return e(format!("the shard count must be in [1, {}], got {count}", Shard::MAX));
        }
        if index >= count {
            return e(format!(
                "the shard index must be in [0, {}] (0-based, below the count {count}), got {index}",
                count - 1
            ));
        }
        Ok(Shard { index, count })
    }
    /// `"K/N"` (0-based `K`).
    pub fn parse(spec: &str) -> Result<Shard, StudyError> {
        let e = |why: &str| StudyError::Shard { spec: spec.into(), why: why.into() };
        let (k, n) = spec.split_once('/').ok_or_else(|| e("expected K/N, e.g. 0/4 (K is 0-based)"))?;
        let k: usize = k.trim().parse().map_err(|_| e("K must be a non-negative integer (0-based)"))?;
        let n: usize = n.trim().parse().map_err(|_| e("N must be a positive integer"))?;
        Shard::new(k, n, spec)
    }
    /// Row `i` belongs to this shard.
    pub fn has(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// How a study is run: threads and shard (neither changes any row).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Exec {
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
    /// Run only this shard's rows (`None`: all rows).
    pub shard: Option<Shard>,
}

impl Exec {
    /// Check the thread count.
    pub fn check(&self) -> Result<(), StudyError> {
        if let Some(n) = self.threads {
            if n == 0 || n > MAX_THREADS {
                return bad(format!("threads = {n}: must be in [1, {MAX_THREADS}]"));
            }
        }
        Ok(())
    }
}

/// A checked study (module doc).
#[derive(Debug, Clone)]
pub struct Study {
    desc: SystemDesc,
    t_end: f64,
    plan: Plan,
    metrics: Vec<MetricSpec>,
    options: MetricOptions,
    /// Recorded paths in use and, per metric, the index into them.
    paths: Vec<String>,
    keep: Vec<bool>,
    alias_index: Vec<usize>,
    steps: u64,
}

impl Study {
    /// Check everything that can be checked before running: the description, `t_end` on
    /// its grid, every path (an instance parameter of the description), the plan (no empty
    /// or non-finite grid, zip lengths, `n`), the metrics (recorded aliases, known names,
    /// a limit for `frac_at_limit`) and the bounds.
    pub fn new(
        desc: SystemDesc,
        t_end: f64,
        plan: Plan,
        metrics: Vec<MetricSpec>,
        options: MetricOptions,
    ) -> Result<Study, StudyError> {
        let plain = |e: crate::Error| e.to_string();
        desc.builder().map_err(|e| StudyError::Bad { what: format!("the system: {}", plain(e)) })?;
        if !(t_end.is_finite() && t_end > 0.0) {
            return bad(format!("t_end = {t_end} must be finite and > 0 (s)"));
        }
        let steps = desc.steps_to(t_end).map_err(|e| StudyError::Bad { what: format!("t_end: {e}") })?;
        let paths = plan.paths();
        if paths.is_empty() {
            return bad("the study varies no parameter: give at least one path");
        }
        for (j, p) in paths.iter().enumerate() {
            if paths[..j].contains(p) {
                return Err(StudyError::Path { path: p.clone(), why: "given twice".into() });
            }
            check_path(&desc, p)?;
        }
        match &plan {
            Plan::Grid { paths, values, zip } => {
                for (p, v) in paths.iter().zip(values) {
                    let g = |why: String| Err(StudyError::Grid { path: p.clone(), why });
                    if v.is_empty() {
                        return g("the array of values is empty".into());
                    }
                    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                        return g(format!("value {x} is not finite"));
                    }
                    if *zip && v.len() != values[0].len() {
                        return g(format!(
                            "zip: {} values, but '{}' has {} (paired arrays must have one length)",
                            v.len(),
                            paths[0],
                            values[0].len()
                        ));
                    }
                }
                let n = values.iter().try_fold(1usize, |a, v| a.checked_mul(v.len()));
                if n.is_none_or(|n| n > MAX_RUNS) {
                    return bad(format!("the grid has more than {MAX_RUNS} rows (the most one study runs)"));
                }
            }
            Plan::MonteCarlo { n, dists, .. } => {
                if *n == 0 || *n > MAX_RUNS {
                    return bad(format!("n = {n} runs: must be in [1, {MAX_RUNS}]"));
                }
                if dists.len() != paths.len() {
                    return bad("one distribution per path");
                }
            }
        }
        let rows = plan.len();
        if (rows as u64).saturating_mul(steps) > MAX_TOTAL_STEPS {
            return bad(format!(
                "{rows} runs x {steps} base steps = {} base steps, more than the limit {MAX_TOTAL_STEPS} of one study",
                rows as u128 * steps as u128
            ));
        }
        if metrics.is_empty() {
            return bad("no metric: give at least one, e.g. #{ w_l: [\"overshoot\"] }");
        }
        let mut used: Vec<String> = Vec::new();
        let mut keep = Vec::new();
        let mut alias_index = Vec::new();
        for m in &metrics {
            let rec = desc.recording.vars.iter().find(|r| r.alias == m.alias).ok_or_else(|| StudyError::Metric {
                alias: m.alias.clone(),
                metric: m.metric.name().into(),
                why: format!(
                    "'{}' is not a recorded alias; recorded: {}",
                    m.alias,
                    desc.recording.vars.iter().map(|r| r.alias.as_str()).collect::<Vec<_>>().join(", ")
                ),
            })?;
            if m.metric == Metric::FracAtLimit && options.limit.is_none_or(|l| !(l.is_finite() && l > 0.0)) {
                return Err(StudyError::Metric {
                    alias: m.alias.clone(),
                    metric: "frac_at_limit".into(),
                    why: "needs the option 'limit' (finite, > 0)".into(),
                });
            }
            let j = match used.iter().position(|p| *p == rec.path) {
                Some(j) => j,
                None => {
                    used.push(rec.path.clone());
                    keep.push(false);
                    used.len() - 1
                }
            };
            if matches!(m.metric, Metric::Step(_)) {
                keep[j] = true;
            }
            alias_index.push(j);
        }
        if let Some((t0, t1)) = options.window {
            if !(t0.is_finite() && t1.is_finite() && t0 <= t1) {
                return bad(format!("window [{t0}, {t1}]: needs finite t0 <= t1"));
            }
        }
        if let Some(l) = options.limit {
            if !(options.tol >= 0.0 && options.tol < l) {
                return bad(format!("tol = {}: needs 0 <= tol < limit = {l}", options.tol));
            }
        }
        Ok(Study { desc, t_end, plan, metrics, options, paths: used, keep, alias_index, steps })
    }

    /// Number of rows (all shards).
    pub fn len(&self) -> usize {
        self.plan.len()
    }
    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Base steps of one run.
    pub fn steps_per_run(&self) -> u64 {
        self.steps
    }
    /// The parameter paths.
    pub fn paths(&self) -> &[String] {
        self.plan.paths()
    }
    /// Column names after `run`: the paths, then `alias.metric`.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = self.paths().to_vec();
        c.extend(self.metrics.iter().map(|m| format!("{}.{}", m.alias, m.metric.name())));
        c
    }
    /// The description of row `i` (the row's values set on the study's description).
    pub fn row_desc(&self, i: usize) -> Result<(Vec<f64>, SystemDesc), String> {
        let vals = self.plan.row(i);
        let mut d = self.desc.clone();
        for (p, x) in self.paths().iter().zip(&vals) {
            d.set_param(p, *x).map_err(|e| e.to_string())?;
        }
        Ok((vals, d))
    }

    /// A 64-bit FNV-1a hash (hex) of everything that determines the table: the description
    /// (JSON), `t_end`, the plan, the metrics and their options.
    pub fn fingerprint(&self) -> String {
        let mut s = self.desc.to_json();
        let _ = write!(s, "\nt_end={}\n{}\n", ryu::Buffer::new().format(self.t_end), self.plan.text());
        for m in &self.metrics {
            let _ = write!(s, "{}.{};", m.alias, m.metric.name());
        }
        s.push_str(&self.options.text());
        format!("{:016x}", fnv1a(s.as_bytes()))
    }

    /// One run: the row's description, built and run with the metrics observer.
    pub fn run_row(&self, i: usize) -> Row {
        let (params, desc) = match self.row_desc(i) {
            Ok(x) => x,
            Err(e) => return Row { run: i, params: self.plan.row(i), metrics: vec![], error: Some(e) },
        };
        let (metrics, error) = run_metrics(&desc, self.t_end, self, |_| {});
        Row { run: i, params, metrics, error }
    }

    /// Run the rows of `exec.shard` (all when `None`) over `exec.threads` threads;
    /// `progress` is called once per finished row (from the worker threads).
    pub fn run(&self, exec: &Exec, progress: &(dyn Fn() + Sync)) -> Result<Table, StudyError> {
        let rows = run_rows(self.len(), exec, progress, |i| self.run_row(i))?;
        Ok(Table {
            columns: self.columns(),
            n_params: self.paths().len(),
            rows,
            fingerprint: self.fingerprint(),
            shard: exec.shard,
            total: self.len(),
        })
    }
}

/// Build `desc`, attach a [`MetricsObserver`] for the study's metrics, run to `t_end`:
/// the metric values, or the error text (with `diverged` metrics set to 1 when the run
/// stopped on a non-finite value).
fn run_metrics(
    desc: &SystemDesc,
    t_end: f64,
    st: &Study,
    extra: impl FnOnce(&mut crate::SystemBuilder),
) -> (Vec<f64>, Option<String>) {
    let rows = (st.steps / desc.recording.every.max(1)) as usize + 2;
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<Vec<f64>, (String, bool)> {
        let mut b = desc.builder().map_err(|e| (e.to_string(), false))?;
        let obs = MetricsObserver::new(&st.paths, &st.keep, desc.recording.every, &st.options, rows);
        let h = b.observe(obs);
        extra(&mut b);
        let mut sys = b.build(desc.base_step, desc.start_time).map_err(|e| (e.to_string(), false))?;
        let r = sys.run_until(t_end);
        if let Err(e) = r {
            let nonfinite = matches!(e, crate::Error::NonFinite { .. });
            return Err((e.to_string(), nonfinite));
        }
        sys.terminate().map_err(|e| (e.to_string(), false))?;
        let o = sys.take_observer(h).ok_or_else(|| ("the metrics observer was lost".to_string(), false))?;
        o.values(&st.metrics, &st.alias_index, &st.options.step).map_err(|e| (e, false))
    }));
    match result {
        Ok(Ok(v)) => (v, None),
        Ok(Err((e, nonfinite))) => {
            let v = if nonfinite {
                st.metrics.iter().map(|m| if m.metric == Metric::Diverged { 1.0 } else { f64::NAN }).collect()
            } else {
                vec![]
            };
            (v, Some(e))
        }
        Err(p) => {
            let msg = p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned());
            (vec![], Some(format!("the run panicked: {}", msg.unwrap_or_else(|| "(no message)".into()))))
        }
    }
}

/// Run `f(i)` for the rows `0..n` of `exec.shard`, over `exec.threads` threads, in row order.
pub fn run_rows<R: Send>(
    n: usize,
    exec: &Exec,
    progress: &(dyn Fn() + Sync),
    f: impl Fn(usize) -> R + Sync,
) -> Result<Vec<R>, StudyError> {
    exec.check()?;
    let mine: Vec<usize> = (0..n).filter(|&i| exec.shard.is_none_or(|s| s.has(i))).collect();
    let work = || {
        mine.par_iter()
            .with_max_len(1)
            .map(|&i| {
                let r = f(i);
                progress();
                r
            })
            .collect::<Vec<R>>()
    };
    match exec.threads {
        None => Ok(work()),
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| StudyError::Bad { what: format!("cannot start {t} worker threads: {e}") })
            .map(|pool| pool.install(work)),
    }
}

/// Check that `path` names a parameter (or input start value) of an instance of `desc`.
fn check_path(desc: &SystemDesc, path: &str) -> Result<(), StudyError> {
    let e = |why: String| StudyError::Path { path: path.into(), why };
    let (i, _) = split_path(path).map_err(|x| e(x.to_string()))?;
    desc.index(i).map_err(|x| e(x.to_string()))?;
    let mut d = desc.clone();
    // the current value, set again: checks that the variable exists and may be set
    let cur = d.param_value(path).map_err(|x| e(x.to_string()))?;
    d.set_param(path, cur).map_err(|x| e(x.to_string()))?;
    d.builder().map_err(|x| e(x.to_string())).map(drop)
}

fn fnv1a(b: &[u8]) -> u64 {
    b.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &x| (h ^ u64::from(x)).wrapping_mul(0x0000_0100_0000_01b3))
}

/// A generic study of rows computed by `f` (used by front ends whose rows are not
/// parameter paths, e.g. `torsion sweep`, which designs a controller per row): each row
/// is built from `row(i)` = `(values, desc)` and measured like a [`Study`] row of `template`.
pub fn run_custom(
    template: &Study,
    n: usize,
    exec: &Exec,
    progress: &(dyn Fn() + Sync),
    row: impl Fn(usize) -> Result<(Vec<f64>, SystemDesc), (Vec<f64>, String)> + Sync,
) -> Result<Vec<Row>, StudyError> {
    run_rows(n, exec, progress, |i| match row(i) {
        Ok((params, d)) => {
            let (metrics, error) = run_metrics(&d, template.t_end, template, |_| {});
            Row { run: i, params, metrics, error }
        }
        Err((params, e)) => Row { run: i, params, metrics: vec![], error: Some(e) },
    })
}

#[cfg(test)]
mod tests;
