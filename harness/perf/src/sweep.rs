//! The hard-wired parallel q sweep: IP and m-IP bench experiments over a grid of inertia ratios,
//! without the study machinery (the baseline of the criterion `study/hardwired_sweep_row`
//! comparison; `torsion sweep` runs `torsion_experiments::qsweep` on `torsion_master::study`).
//!
//! Each run is the description of [`for_q`] (the experiment of `torsion sweep`: the load side
//! of bench (0, 5), `jm = q jl/(1 − q)`, CRA design of 000 eq. 23 or 41 denormalized by
//! eqs. 7–10, 10 rad/s step, 1 ms base step) replayed into a builder with a [`StepMetrics`]
//! observer that keeps the figures of the load-speed step response online (memory independent
//! of the horizon). Runs are independent and go to rayon's pool. Settings, results and their
//! summary are `torsion sweep`'s own types ([`Config`], [`Run`], [`Sweep`]).
//!
//! Grid: run `i` uses controller `ctrls[i mod c]` and `q = q_min + j (q_max − q_min)/(n − 1)`,
//! `j = ⌊i/c⌋`, `n = ⌈runs/c⌉` (1000 runs, IP and m-IP: 500 values of q each, both ends included).

use crate::error::Error;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::time::Instant;
use torsion_design::Controller;
pub use torsion_experiments::qsweep::{Config, Metrics, Run, Sweep};
use torsion_experiments::workloads::for_q;
use torsion_master::{Observer, SystemView, VarId};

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
    /// The figures so far, in `torsion sweep`'s [`Metrics`] but with this baseline's own
    /// definitions: the settling time is the last observed time outside the band (the horizon
    /// if outside at the end), the fraction at the limit counts `ctrl.at_limit ≠ 0`.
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
    cfg.check().map_err(|what| Error::BadSweep { what })?;
    if cfg.threads == Some(0) {
        return Err(Error::BadSweep { what: "threads must be >= 1".into() });
    }
    let work = || {
        let start = Instant::now();
        let runs: Vec<Run> = (0..cfg.runs)
            .into_par_iter()
            .map(|i| {
                let (ctrl, q) = cfg.point(i);
                let outcome = ctrl
                    .parse::<Controller>()
                    .map_err(|e| e.to_string())
                    .and_then(|c| run_one(c, q, cfg.t_end).map_err(|e| e.to_string()));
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
