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
mod errors;
mod metrics;
pub mod observe;
mod plan;
mod run;
mod shards;
mod table;

pub use dist::{Dist, SplitMix64};
pub use errors::{DistProblem, GridProblem, MergeProblem, MetricProblem, PathProblem, ShardRule, StudyError};
pub use metrics::{Metric, MetricOptions, MetricSpec, StepField, METRICS};
pub use observe::MetricsObserver;
pub use plan::Plan;
pub use run::{run_custom, run_rows, Deadline, EngineRun, RowEngine};
use run::{run_engine, run_metrics, serialized};
pub use shards::{Exec, Shard};
pub use table::{merge, MergeReport, Row, Table};

use crate::desc::SystemDesc;
use crate::split_path;
use std::fmt::Write as _;

/// Most rows of one study.
pub const MAX_RUNS: usize = 1_000_000;
/// Most base steps of one study (all rows together).
pub const MAX_TOTAL_STEPS: u64 = 10_000_000_000;
/// Most worker threads.
pub const MAX_THREADS: usize = 256;
/// Default Monte Carlo seed.
pub const DEFAULT_SEED: u64 = 20_240_615;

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
    /// Runs the rows instead of the master ([`Study::with_engine`]).
    engine: Option<std::sync::Arc<dyn RowEngine>>,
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
        desc.builder().map_err(|e| StudyError::System { error: plain(e) })?;
        if !(t_end.is_finite() && t_end > 0.0) {
            return Err(StudyError::TEnd { t_end });
        }
        let steps = desc.steps_to(t_end).map_err(|e| StudyError::TEndGrid { why: e.to_string() })?;
        let paths = plan.paths();
        if paths.is_empty() {
            return Err(StudyError::NoPath);
        }
        for (j, p) in paths.iter().enumerate() {
            if paths[..j].contains(p) {
                return Err(StudyError::Path { path: p.clone(), why: PathProblem::GivenTwice });
            }
            check_path(&desc, p)?;
        }
        match &plan {
            Plan::Grid { paths, values, zip } => {
                for (p, v) in paths.iter().zip(values) {
                    let g = |why: GridProblem| Err(StudyError::Grid { path: p.clone(), why });
                    if v.is_empty() {
                        return g(GridProblem::Empty);
                    }
                    if let Some(&value) = v.iter().find(|x| !x.is_finite()) {
                        return g(GridProblem::NotFinite { value });
                    }
                    if *zip && v.len() != values[0].len() {
                        return g(GridProblem::ZipLength {
                            len: v.len(),
                            first: paths[0].clone(),
                            first_len: values[0].len(),
                        });
                    }
                }
                let n = values.iter().try_fold(1usize, |a, v| a.checked_mul(v.len()));
                if n.is_none_or(|n| n > MAX_RUNS) {
                    return Err(StudyError::GridTooLarge { max: MAX_RUNS });
                }
            }
            Plan::MonteCarlo { n, dists, .. } => {
                if *n == 0 || *n > MAX_RUNS {
                    return Err(StudyError::Runs { n: *n, max: MAX_RUNS });
                }
                if dists.len() != paths.len() {
                    return Err(StudyError::DistCount { dists: dists.len(), paths: paths.len() });
                }
            }
        }
        let rows = plan.len();
        if (rows as u64).saturating_mul(steps) > MAX_TOTAL_STEPS {
            return Err(StudyError::TooManySteps { rows, steps, limit: MAX_TOTAL_STEPS });
        }
        if metrics.is_empty() {
            return Err(StudyError::NoMetric);
        }
        let mut used: Vec<String> = Vec::new();
        let mut keep = Vec::new();
        let mut alias_index = Vec::new();
        for m in &metrics {
            let rec = desc.recording.vars.iter().find(|r| r.alias == m.alias).ok_or_else(|| StudyError::Metric {
                alias: m.alias.clone(),
                metric: m.metric.name().into(),
                why: MetricProblem::NotRecorded {
                    alias: m.alias.clone(),
                    recorded: desc.recording.vars.iter().map(|r| r.alias.clone()).collect(),
                },
            })?;
            if m.metric == Metric::FracAtLimit && options.limit.is_none_or(|l| !(l.is_finite() && l > 0.0)) {
                return Err(StudyError::Metric {
                    alias: m.alias.clone(),
                    metric: "frac_at_limit".into(),
                    why: MetricProblem::NeedsLimit,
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
                return Err(StudyError::Window { t0, t1 });
            }
            let (start, end) = (desc.start_time, t_end);
            if t1 < start || t0 > end {
                return Err(StudyError::WindowOutside { t0, t1, start, end });
            }
        }
        if let Some(l) = options.limit {
            if !(options.tol >= 0.0 && options.tol < l) {
                return Err(StudyError::Tol { tol: options.tol, limit: l });
            }
        }
        Ok(Study { desc, t_end, plan, metrics, options, paths: used, keep, alias_index, steps, engine: None })
    }

    /// The study with its rows run by `engine` (the generated code of the description,
    /// `torsion_codegen::compiled`); a row the engine leaves ([`EngineRun::Master`]) runs on the
    /// master. The table and its fingerprint are those of the master's rows.
    pub fn with_engine(mut self, engine: std::sync::Arc<dyn RowEngine>) -> Study {
        self.engine = Some(engine);
        self
    }

    /// The description of the study (its rows set parameters on it).
    pub fn desc(&self) -> &SystemDesc {
        &self.desc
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
        format!("{:016x}", torsion_core::fnv1a64(s.as_bytes()))
    }

    /// One run: the row's description, built and run with the metrics observer.
    pub fn run_row(&self, i: usize) -> Row {
        self.run_row_until(i, None)
    }

    fn run_row_until(&self, i: usize, deadline: Option<Deadline>) -> Row {
        let (params, desc) = match self.row_desc(i) {
            Ok(x) => x,
            Err(e) => return Row { run: i, params: self.plan.row(i), metrics: vec![], error: Some(e), ended: None },
        };
        if let Some(r) = self.engine.as_deref().and_then(|e| run_engine(e, &desc, self, deadline)) {
            let (metrics, error) = r;
            return Row { run: i, params, metrics, error, ended: None };
        }
        let (metrics, error, ended) = match deadline {
            Some(d) => run_metrics(&desc, self.t_end, self, run::watch(d)),
            None => run_metrics(&desc, self.t_end, self, |_| {}),
        };
        Row { run: i, params, metrics, error, ended }
    }

    /// Run the rows of `exec.shard` (all when `None`) over `exec.threads` threads;
    /// `progress` is called once per finished row (from the worker threads).
    pub fn run(&self, exec: &Exec, progress: &(dyn Fn() + Sync)) -> Result<Table, StudyError> {
        self.run_until(exec, progress, None)
    }

    /// [`Study::run`] within `deadline`: once it has passed, the running rows stop (within
    /// 1024 base steps), no further row starts, and the result is [`StudyError::TimeLimit`]
    /// with the number of rows that had finished.
    pub fn run_until(
        &self,
        exec: &Exec,
        progress: &(dyn Fn() + Sync),
        deadline: Option<Deadline>,
    ) -> Result<Table, StudyError> {
        let rows = run_rows(self.len(), &serialized(&self.desc, exec), progress, |i| {
            if deadline.is_some_and(|d| d.passed()) {
                return None;
            }
            Some(self.run_row_until(i, deadline))
        })?;
        if let Some(d) = deadline.filter(|_| rows.iter().any(|r| r.as_ref().is_none_or(stopped))) {
            let done = rows.iter().flatten().filter(|r| !stopped(r)).count();
            return Err(StudyError::TimeLimit { limit_s: d.limit.as_secs_f64(), done, rows: rows.len() });
        }
        let rows = rows.into_iter().flatten().collect();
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

/// A row stopped by its deadline ([`Deadline`]).
fn stopped(r: &Row) -> bool {
    r.error.as_deref().is_some_and(|e| e.contains(run::STOPPED))
}

/// Check that `path` names a parameter (or input start value) of an instance of `desc`.
fn check_path(desc: &SystemDesc, path: &str) -> Result<(), StudyError> {
    let e = |why: String| StudyError::Path { path: path.into(), why: PathProblem::NotSettable(why) };
    let (i, _) = split_path(path).map_err(|x| e(x.to_string()))?;
    desc.index(i).map_err(|x| e(x.to_string()))?;
    let mut d = desc.clone();
    // the current value, set again: checks that the variable exists and may be set
    let cur = d.param_value(path).map_err(|x| e(x.to_string()))?;
    d.set_param(path, cur).map_err(|x| e(x.to_string()))?;
    d.builder().map_err(|x| e(x.to_string())).map(drop)
}

#[cfg(test)]
mod tests;
