//! The q sweep of `torsion sweep` on the study machinery ([`torsion_master::study`]).
//!
//! Run `i` uses controller `ctrls[i mod c]` and `q = q_min + j (q_max − q_min)/(n − 1)`,
//! `j = ⌊i/c⌋`, `n = ⌈runs/c⌉` (1000 runs, IP and m-IP: 500 values of q each, both ends
//! included). Its system is [`Experiment::desc`] on the load side of bench (0, 5) with the
//! motor inertia for the ratio, `jm = q jl/(1 − q)` (000 eq. 5; `ω_a` is the same for every
//! `q`), the CRA design of 000 eq. 23 (IP) or 41 (m-IP) denormalized by eqs. 7–10, a 10 rad/s
//! step at t = 0, encoder feedback, the bench's ±3.84 N·m limit and a 1 ms base step.
//!
//! Figures per run (streamed by the study's metrics observer), `y_final = r` = the step:
//! `w_l` overshoot and 2 % settling time (`step_info`, python-control's definitions), the
//! peak `|tau|`, the fraction of samples with `|tau|` at the limit, `r − w_l(t_end)`.

use crate::bench::BenchParams;
use crate::design;
use crate::experiment::Experiment;
use std::fmt::Write as _;
use std::time::{Duration, Instant};
use torsion_design::Controller;
use torsion_master::metrics::StepOptions;
use torsion_master::study::{self, Exec, Metric, MetricOptions, MetricSpec, Plan, Row, StepField, Study};

/// Controllers of the sweep (000 Fig. 2): block kind `"IP"` or `"MIP"`.
pub const CONTROLLERS: [&str; 2] = ["IP", "MIP"];

/// Figures of the load-speed step response of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// `step_info` overshoot of `w_l` against `r` (%).
    pub overshoot_pct: f64,
    /// `step_info` 2 % settling time of `w_l` against `r` (s; `inf` if never settled).
    pub settling_time: f64,
    /// `max |tau|` of the applied torque (N·m).
    pub peak_torque: f64,
    /// Fraction of samples with `|tau| ≥ limit − 1e-9·limit`.
    pub at_limit: f64,
    /// `r − w_l` at the end (rad/s).
    pub final_error: f64,
}

/// Sweep settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Total number of runs (split over the controllers).
    pub runs: usize,
    /// Smallest inertia ratio `q = Jm/(Jm + Jl)`, in (0, 1).
    pub q_min: f64,
    /// Largest `q`, in `[q_min, 1)`.
    pub q_max: f64,
    /// Block kinds, each `"IP"` or `"MIP"`.
    pub ctrls: Vec<&'static str>,
    /// Horizon of each run (s).
    pub t_end: f64,
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
}

impl Default for Config {
    /// 1000 runs, q from 0.1 to 0.9, IP and m-IP, 4 s.
    fn default() -> Self {
        Config { runs: 1000, q_min: 0.1, q_max: 0.9, ctrls: CONTROLLERS.to_vec(), t_end: 4.0, threads: None }
    }
}

impl Config {
    /// Check the settings (the error names the setting, its value and the allowed range).
    pub fn check(&self) -> Result<(), String> {
        if self.ctrls.is_empty() {
            return Err("no controller given".into());
        }
        if let Some(c) = self.ctrls.iter().find(|c| !CONTROLLERS.contains(c)) {
            return Err(format!("controller '{c}' is not one of IP, MIP"));
        }
        if self.runs == 0 || self.runs > study::MAX_RUNS {
            return Err(format!("runs = {} must be in [1, {}]", self.runs, study::MAX_RUNS));
        }
        if !(self.q_min > 0.0 && self.q_max < 1.0 && self.q_min <= self.q_max) {
            return Err(format!("need 0 < q_min <= q_max < 1, got q_min = {}, q_max = {}", self.q_min, self.q_max));
        }
        if !(self.t_end.is_finite() && self.t_end > 0.0) {
            return Err(format!("t_end = {} must be finite and > 0", self.t_end));
        }
        Ok(())
    }

    /// `(controller, q)` of run `i` (module docs).
    pub fn point(&self, i: usize) -> (&'static str, f64) {
        let c = self.ctrls.len();
        let n = self.runs.div_ceil(c);
        let j = i / c;
        let q = if n <= 1 { self.q_min } else { self.q_min + j as f64 * (self.q_max - self.q_min) / (n - 1) as f64 };
        (self.ctrls[i % c], q)
    }
}

/// The experiment of one run (module doc).
pub fn experiment(ctrl: &str, q: f64) -> Result<Experiment, String> {
    if !(q > 0.0 && q < 1.0) {
        return Err(format!("q = {q} must lie in (0, 1)"));
    }
    let mut p = BenchParams::paper(0, 5).map_err(|e| e.to_string())?;
    p.jm = q * p.jl / (1.0 - q);
    p.q = q;
    let kind = match ctrl {
        "IP" => Controller::Ip,
        "MIP" => Controller::Mip,
        other => return Err(format!("controller '{other}' is not one of IP, MIP")),
    };
    let g = design::cra(&p, kind).map_err(|e| e.to_string())?.gains;
    let mut e = Experiment::new(p, kind, kind.restrict(&g));
    e.base_step = Some(1e-3);
    Ok(e)
}

/// One run's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Block kind, `"IP"` or `"MIP"`.
    pub ctrl: &'static str,
    /// Inertia ratio `q` of the run.
    pub q: f64,
    /// The figures, or the error message of the failed design or simulation.
    pub outcome: Result<Metrics, String>,
}

/// All runs in grid order, with the wall time.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The settings swept.
    pub config: Config,
    /// One per run, in run order.
    pub runs: Vec<Run>,
    /// Wall time of all runs.
    pub wall: Duration,
    /// Worker threads used.
    pub threads: usize,
    /// Base steps simulated in total.
    pub steps: u64,
}

/// The figures of `torsion sweep` for a bench experiment: `w_l` overshoot, settling time and
/// `ss_error` against the step, `tau` max and fraction at the limit (tolerance `1e-9 limit`).
pub fn metrics(e: &Experiment) -> (Vec<MetricSpec>, MetricOptions) {
    let spec = |alias: &str, metric| MetricSpec { alias: alias.into(), metric };
    let metrics = vec![
        spec("w_l", Metric::Step(StepField::Overshoot)),
        spec("w_l", Metric::Step(StepField::SettlingTime)),
        spec("tau", Metric::MaxAbs),
        spec("tau", Metric::FracAtLimit),
        spec("w_l", Metric::Step(StepField::SsError)),
    ];
    let options = MetricOptions {
        step: StepOptions { y_final: Some(e.step), ..StepOptions::default() },
        limit: Some(e.limit),
        tol: 1e-9 * e.limit,
        ..MetricOptions::default()
    };
    (metrics, options)
}

/// The study whose metrics every run measures (its plan is only a placeholder: the rows are
/// designed per `q` by [`run`]).
fn template(cfg: &Config) -> Result<Study, String> {
    let e = experiment(cfg.ctrls[0], cfg.q_min)?;
    let d = e.desc().map_err(|e| e.to_string())?;
    let (metrics, options) = metrics(&e);
    let plan = Plan::Grid { paths: vec!["ref.amplitude".into()], values: vec![vec![e.step]], zip: false };
    Study::new(d, cfg.t_end, plan, metrics, options).map_err(|e| e.to_string())
}

/// Run the sweep; `progress` is called once per finished run.
pub fn run(cfg: &Config, progress: &(dyn Fn() + Sync)) -> Result<Sweep, String> {
    cfg.check()?;
    let st = template(cfg)?;
    let exec = Exec { threads: cfg.threads, shard: None };
    let start = Instant::now();
    let rows: Vec<Row> = study::run_custom(&st, cfg.runs, &exec, progress, |i| {
        let (ctrl, q) = cfg.point(i);
        experiment(ctrl, q)
            .and_then(|e| e.desc().map_err(|e| e.to_string()))
            .map(|d| (vec![q], d))
            .map_err(|e| (vec![q], e))
    })
    .map_err(|e| e.to_string())?;
    let wall = start.elapsed();
    let threads = cfg.threads.unwrap_or_else(rayon_threads);
    let runs: Vec<Run> = rows
        .into_iter()
        .map(|r| {
            let (ctrl, q) = cfg.point(r.run);
            let outcome = match r.error {
                Some(e) => Err(e),
                None => Ok(Metrics {
                    overshoot_pct: r.metrics[0],
                    settling_time: r.metrics[1],
                    peak_torque: r.metrics[2],
                    at_limit: r.metrics[3],
                    final_error: r.metrics[4],
                }),
            };
            Run { ctrl, q, outcome }
        })
        .collect();
    let steps = runs.iter().filter(|r| r.outcome.is_ok()).count() as u64 * st.steps_per_run();
    Ok(Sweep { config: cfg.clone(), runs, wall, threads, steps })
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl Sweep {
    /// Text summary: per controller a table at q ≈ 0.1, 0.2, …, 0.9, the failures, and the wall time.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let c = &self.config;
        let _ = writeln!(
            s,
            "q sweep: {} runs, q from {} to {}, controllers {}, {} s each, {} thread(s)",
            self.runs.len(),
            c.q_min,
            c.q_max,
            c.ctrls.join(" and "),
            c.t_end,
            self.threads
        );
        for &k in &c.ctrls {
            let mine: Vec<&Run> = self.runs.iter().filter(|r| r.ctrl == k).collect();
            let ok: Vec<(f64, Metrics)> =
                mine.iter().filter_map(|r| r.outcome.as_ref().ok().map(|m| (r.q, *m))).collect();
            let _ = writeln!(s, "\n{}: {} runs, {} ok, {} failed", k, mine.len(), ok.len(), mine.len() - ok.len());
            let _ = writeln!(
                s,
                "  {:>6} {:>13} {:>12} {:>12} {:>9} {:>12}",
                "q", "overshoot %", "settle 2% s", "peak tau Nm", "at limit", "final err"
            );
            for target in (1..=9).map(|i| i as f64 / 10.0) {
                if let Some((q, m)) = ok
                    .iter()
                    .filter(|(q, _)| (q - target).abs() <= 0.05)
                    .min_by(|a, b| (a.0 - target).abs().total_cmp(&(b.0 - target).abs()))
                {
                    let _ = writeln!(
                        s,
                        "  {q:>6.4} {:>13.2} {:>12.3} {:>12.3} {:>8.1}% {:>12.2e}",
                        m.overshoot_pct,
                        m.settling_time,
                        m.peak_torque,
                        100.0 * m.at_limit,
                        m.final_error
                    );
                }
            }
            if let Some((q, m)) = ok.iter().min_by(|a, b| a.1.settling_time.total_cmp(&b.1.settling_time)) {
                let _ = writeln!(
                    s,
                    "  fastest settling: q = {q:.4}, {:.3} s, overshoot {:.2} %",
                    m.settling_time, m.overshoot_pct
                );
            }
            for r in mine.iter().filter(|r| r.outcome.is_err()).take(3) {
                let _ =
                    writeln!(s, "  failed at q = {:.4}: {}", r.q, r.outcome.as_ref().err().map_or("", |e| e.as_str()));
            }
        }
        let secs = self.wall.as_secs_f64();
        let _ = writeln!(
            s,
            "\nwall time {:.3} s for {} runs ({:.0} runs/s, {:.1} M base steps/s)",
            secs,
            self.runs.len(),
            self.runs.len() as f64 / secs,
            self.steps as f64 / secs / 1e6
        );
        s
    }
}
