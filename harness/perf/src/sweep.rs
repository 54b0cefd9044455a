//! The hard-wired parallel q sweep: IP and m-IP bench experiments over a grid of inertia ratios,
//! without the study machinery (the baseline of the criterion `study/hardwired_sweep_row`
//! comparison; `torsion sweep` runs `torsion_script::qsweep` on `torsion_master::study`).
//!
//! Each run is the description of [`for_q`] (the experiment of `torsion sweep`: the load side
//! of bench (0, 5), `jm = q jl/(1 − q)`, CRA design of 000 eq. 23 or 41 denormalized by
//! eqs. 7–10, 10 rad/s step, 1 ms base step) replayed into a builder with a [`StepMetrics`]
//! observer that keeps the figures of the load-speed step response online (memory independent
//! of the horizon). Runs are independent and go to rayon's pool.
//!
//! Grid: run `i` uses controller `ctrls[i mod c]` and `q = q_min + j (q_max − q_min)/(n − 1)`,
//! `j = ⌊i/c⌋`, `n = ⌈runs/c⌉` (1000 runs, IP and m-IP: 500 values of q each, both ends included).

use crate::error::Error;
use crate::experiment::for_q;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::time::{Duration, Instant};
use torsion_design::Controller;
use torsion_master::{Observer, SystemView, VarId};

/// Figures of the load-speed step response of one run (000 Figs. 13–14 are judged on `w_l`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// `(max w_l − r)/r`, percent (0 when `w_l` never exceeds `r`).
    pub overshoot_pct: f64,
    /// Last time `w_l` was outside `r ± 2 %` (s); the horizon if it is outside at the end.
    pub settling_time: f64,
    /// `max |tau|` of the applied torque (N·m).
    pub peak_torque: f64,
    /// Fraction of observed points with the controller at its limit (`ctrl.at_limit ≠ 0`).
    pub at_limit: f64,
    /// `r − w_l` at the end (rad/s).
    pub final_error: f64,
}

/// Online step-response metrics of `plant.w_l` against the step height `r` (overshoot, and
/// the settling time as the last point outside the band `r ± band·|r|`), of the applied torque
/// `ctrl.u` and of the controller's limit flag `ctrl.at_limit`.
#[derive(Debug, Clone)]
pub struct StepMetrics {
    r: f64,
    band: f64,
    ids: Option<[VarId; 3]>,
    max_wl: f64,
    last_out: f64,
    outside_now: bool,
    peak_tau: f64,
    limit_steps: u64,
    points: u64,
    last_wl: f64,
    t_last: f64,
}

impl StepMetrics {
    /// Metrics against the step height `r` with a settling band of `band` (relative, e.g. 0.02).
    pub fn new(r: f64, band: f64) -> Self {
        StepMetrics {
            r,
            band,
            ids: None,
            max_wl: f64::NEG_INFINITY,
            last_out: 0.0,
            outside_now: false,
            peak_tau: 0.0,
            limit_steps: 0,
            points: 0,
            last_wl: 0.0,
            t_last: 0.0,
        }
    }
    /// The figures so far.
    pub fn metrics(&self) -> Metrics {
        let over = if self.max_wl > self.r { 100.0 * (self.max_wl - self.r) / self.r.abs() } else { 0.0 };
        Metrics {
            overshoot_pct: over,
            settling_time: if self.outside_now { self.t_last } else { self.last_out },
            peak_torque: self.peak_tau,
            at_limit: self.limit_steps as f64 / self.points.max(1) as f64,
            final_error: self.r - self.last_wl,
        }
    }
}

impl Observer for StepMetrics {
    fn attach(&mut self, sys: &SystemView<'_>) -> Result<(), torsion_master::Error> {
        self.ids = Some([sys.resolve("plant.w_l")?, sys.resolve("ctrl.u")?, sys.resolve("ctrl.at_limit")?]);
        Ok(())
    }
    fn observe(&mut self, _k: u64, t: f64, sys: &SystemView<'_>) -> Result<(), torsion_master::Error> {
        let Some([i_wl, i_tau, i_lim]) = self.ids else {
            return Err(torsion_master::Error::Recorder { what: "StepMetrics observed before attach".into() });
        };
        let (wl, tau, lim) = (sys.value(i_wl), sys.value(i_tau), sys.value(i_lim));
        self.max_wl = self.max_wl.max(wl);
        self.outside_now = (wl - self.r).abs() > self.band * self.r.abs();
        if self.outside_now {
            self.last_out = t;
        }
        self.peak_tau = self.peak_tau.max(tau.abs());
        self.limit_steps += (lim != 0.0) as u64;
        self.points += 1;
        self.last_wl = wl;
        self.t_last = t;
        Ok(())
    }
}

/// Sweep settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Total number of runs (split over the controllers).
    pub runs: usize,
    /// Smallest inertia ratio of the grid, `> 0`.
    pub q_min: f64,
    /// Largest inertia ratio of the grid, `< 1`.
    pub q_max: f64,
    /// The controllers, used in turn (IP and m-IP: the designs of [`for_q`]).
    pub ctrls: Vec<Controller>,
    /// Horizon of each run (s).
    pub t_end: f64,
    /// Worker threads (`None`: rayon's default, one per core).
    pub threads: Option<usize>,
}

impl Default for Config {
    /// 1000 runs, q from 0.1 to 0.9, IP and m-IP, 4 s.
    fn default() -> Self {
        Config {
            runs: 1000,
            q_min: 0.1,
            q_max: 0.9,
            ctrls: vec![Controller::Ip, Controller::Mip],
            t_end: 4.0,
            threads: None,
        }
    }
}

impl Config {
    fn check(&self) -> Result<(), Error> {
        let bad = |what: String| Err(Error::BadSweep { what });
        if self.ctrls.is_empty() {
            return bad("no controller given".into());
        }
        if self.runs == 0 {
            return bad("runs must be >= 1".into());
        }
        if !(self.q_min > 0.0 && self.q_max < 1.0 && self.q_min <= self.q_max) {
            return bad(format!("need 0 < q_min <= q_max < 1, got q_min = {}, q_max = {}", self.q_min, self.q_max));
        }
        if !(self.t_end.is_finite() && self.t_end > 0.0) {
            return bad(format!("t_end = {} must be finite and > 0", self.t_end));
        }
        if self.threads == Some(0) {
            return bad("threads must be >= 1".into());
        }
        Ok(())
    }

    /// `(controller, q)` of run `i` (module docs).
    pub fn point(&self, i: usize) -> (Controller, f64) {
        let c = self.ctrls.len();
        let n = self.runs.div_ceil(c);
        let j = i / c;
        let q = if n <= 1 { self.q_min } else { self.q_min + j as f64 * (self.q_max - self.q_min) / (n - 1) as f64 };
        (self.ctrls[i % c], q)
    }
}

/// One run's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The controller of the run.
    pub ctrl: Controller,
    /// The inertia ratio of the run.
    pub q: f64,
    /// The figures, or the error message of the failed design or simulation.
    pub outcome: Result<Metrics, String>,
}

/// All runs in grid order, with the wall time of the whole sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The settings it ran with.
    pub config: Config,
    /// Every run, in grid order.
    pub runs: Vec<Run>,
    /// Wall time of the whole sweep.
    pub wall: Duration,
    /// Worker threads used.
    pub threads: usize,
    /// Base steps simulated in total.
    pub steps: u64,
}

/// One run: design, description, build, simulate to `t_end` (s), metrics.
pub fn run_one(ctrl: Controller, q: f64, t_end: f64) -> Result<Metrics, Error> {
    let e = for_q(ctrl, q)?;
    let d = e.desc()?;
    let mut b = d.builder()?;
    let m = b.observe(StepMetrics::new(e.step, 0.02));
    let mut sys = b.build(d.base_step, d.start_time)?;
    sys.run_steps((t_end / d.base_step).round() as u64)?;
    Ok(sys.observer(m).map(StepMetrics::metrics).expect("the metrics observer is attached to this system"))
}

/// Run the sweep in parallel; `progress` is advanced by one per finished run.
pub fn run(cfg: &Config, progress: Option<&ProgressBar>) -> Result<Sweep, Error> {
    cfg.check()?;
    let work = || {
        let start = Instant::now();
        let runs: Vec<Run> = (0..cfg.runs)
            .into_par_iter()
            .map(|i| {
                let (ctrl, q) = cfg.point(i);
                let outcome = run_one(ctrl, q, cfg.t_end).map_err(|e| e.to_string());
                if let Some(p) = progress {
                    p.inc(1);
                }
                Run { ctrl, q, outcome }
            })
            .collect();
        (runs, start.elapsed(), rayon::current_num_threads())
    };
    let (runs, wall, threads) = match cfg.threads {
        None => work(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| Error::BadSweep { what: format!("thread pool of {n}: {e}") })?
            .install(work),
    };
    let per_run = (cfg.t_end / 1e-3).round() as u64;
    let steps = runs.iter().filter(|r| r.outcome.is_ok()).count() as u64 * per_run;
    Ok(Sweep { config: cfg.clone(), runs, wall, threads, steps })
}

/// [`run`] with an indicatif progress bar on stderr (hidden when stderr is not a terminal).
pub fn run_with_progress(cfg: &Config) -> Result<Sweep, Error> {
    let pb = ProgressBar::new(cfg.runs as u64);
    pb.set_style(
        ProgressStyle::with_template("{spinner} q sweep [{bar:40}] {pos}/{len} runs, {elapsed_precise} ({eta} left)")
            .expect("the progress template is valid")
            .progress_chars("=> "),
    );
    let r = run(cfg, Some(&pb));
    pb.finish_and_clear();
    r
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
            c.ctrls.iter().map(|k| k.kind()).collect::<Vec<_>>().join(" and "),
            c.t_end,
            self.threads
        );
        for &k in &c.ctrls {
            let mine: Vec<&Run> = self.runs.iter().filter(|r| r.ctrl == k).collect();
            let ok: Vec<(f64, Metrics)> =
                mine.iter().filter_map(|r| r.outcome.as_ref().ok().map(|m| (r.q, *m))).collect();
            let _ =
                writeln!(s, "\n{}: {} runs, {} ok, {} failed", k.kind(), mine.len(), ok.len(), mine.len() - ok.len());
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
