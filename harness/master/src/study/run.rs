//! Running rows: over the threads of [`Exec`], each built and measured with a
//! [`MetricsObserver`]; a failed row keeps its error text.

use super::{Exec, Metric, MetricsObserver, Row, Study, StudyError};
use crate::desc::SystemDesc;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// A wall-clock deadline for the rows of a study (the script runner's `--timeout`): a row
/// running when it passes stops within 1024 base steps, the rows after it are not started,
/// and [`super::Study::run_until`] returns [`StudyError::TimeLimit`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Deadline {
    /// When the time is up.
    pub at: Instant,
    /// The time limit it stands for (named in the error).
    pub limit: Duration,
}

impl Deadline {
    /// The time is up.
    pub fn passed(&self) -> bool {
        Instant::now() >= self.at
    }
}

/// The error text of a row stopped by its [`Deadline`].
pub(super) const STOPPED: &str = "stopped: the study's time limit was reached";

/// Base steps between two looks at the clock in a row with a [`Deadline`].
const CLOCK_EVERY: u64 = 1024;

/// An observer that fails the run once `d` has passed (looked at every [`CLOCK_EVERY`] steps).
pub(super) fn watch(d: Deadline) -> impl FnOnce(&mut crate::SystemBuilder) {
    move |b| {
        b.observe(crate::FnObserver(move |k: u64, _t: f64, _v: &crate::SystemView<'_>| {
            #[allow(clippy::manual_is_multiple_of)] // u64::is_multiple_of needs Rust 1.87 (workspace: 1.85)
            if k % CLOCK_EVERY == 0 && d.passed() {
                return Err(crate::Error::Other(STOPPED.into()));
            }
            Ok(())
        }));
    }
}

/// What a [`RowEngine`] made of a row.
#[derive(Debug)]
pub enum EngineRun {
    /// The run reached `t_end`; the observer has sampled every point of the recorder's grid.
    Done(MetricsObserver),
    /// The [`Deadline`] passed during the run.
    Stopped,
    /// The row is left to the master (e.g. a value that is not finite: the master's error names
    /// the instance that made it, and the row's table text is the master's).
    Master,
}

/// Runs the rows of a [`super::Study`] instead of the master ([`super::Study::with_engine`]):
/// torsion-codegen's generated code of the description, built once for every row.
pub trait RowEngine: Send + Sync + std::fmt::Debug {
    /// Run `desc` (the study's description with the row's values) from its start time to `t_end`,
    /// giving `obs` the values of [`MetricsObserver::paths`] at every point of the recorder's grid
    /// ([`MetricsObserver::push_row`]); stop once `deadline` has passed.
    fn run(&self, desc: &SystemDesc, t_end: f64, obs: MetricsObserver, deadline: Option<Deadline>) -> EngineRun;
}

/// A row by `engine`: the metric values or the error text, as [`run_metrics`] gives them; `None`
/// when the engine leaves the row to the master (or panicked).
pub(super) fn run_engine(
    engine: &dyn RowEngine,
    desc: &SystemDesc,
    st: &Study,
    deadline: Option<Deadline>,
) -> Option<(Vec<f64>, Option<String>)> {
    let rows = (st.steps / desc.recording.every.max(1)) as usize + 2;
    let obs = MetricsObserver::new(&st.paths, &st.keep, desc.recording.every, &st.options, rows)
        .for_metrics(&st.metrics, &st.alias_index);
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| engine.run(desc, st.t_end, obs, deadline)));
    match r.ok()? {
        EngineRun::Done(o) => Some(match o.values(&st.metrics, &st.alias_index, &st.options.step) {
            Ok(v) => (v, None),
            Err(e) => (vec![], Some(e)),
        }),
        EngineRun::Stopped => Some((vec![], Some(crate::Error::Other(STOPPED.into()).to_string()))),
        EngineRun::Master => None,
    }
}

/// Build `desc`, attach a [`MetricsObserver`] for the study's metrics, run to `t_end`:
/// the metric values, or the error text (with `diverged` metrics set to 1 when the run
/// stopped on a non-finite value), and who ended the run early (`<instance> at t = <t> s`).
pub(super) fn run_metrics(
    desc: &SystemDesc,
    t_end: f64,
    st: &Study,
    extra: impl FnOnce(&mut crate::SystemBuilder),
) -> (Vec<f64>, Option<String>, Option<String>) {
    let rows = (st.steps / desc.recording.every.max(1)) as usize + 2;
    let mut ended = None;
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<Vec<f64>, (String, bool)> {
        let mut b = desc.builder().map_err(|e| (e.to_string(), false))?;
        let obs = MetricsObserver::new(&st.paths, &st.keep, desc.recording.every, &st.options, rows)
            .for_metrics(&st.metrics, &st.alias_index);
        let h = b.observe(obs);
        extra(&mut b);
        let mut sys = b.build(desc.base_step, desc.start_time).map_err(|e| (e.to_string(), false))?;
        let r = sys.run_until(t_end);
        let r = match r {
            Ok(r) => r,
            Err(e) => {
                let nonfinite = matches!(e, crate::Error::NonFinite { .. });
                return Err((e.to_string(), nonfinite));
            }
        };
        ended = r.ended.map(|e| format!("{} at t = {} s", e.instance, torsion_core::Num(e.time)));
        sys.terminate().map_err(|e| (e.to_string(), false))?;
        let o = sys.take_observer(h).ok_or_else(|| ("the metrics observer was lost".to_string(), false))?;
        o.values(&st.metrics, &st.alias_index, &st.options.step).map_err(|e| (e, false))
    }));
    match result {
        Ok(Ok(v)) => (v, None, ended),
        Ok(Err((e, nonfinite))) => {
            let v = if nonfinite {
                st.metrics.iter().map(|m| if m.metric == Metric::Diverged { 1.0 } else { f64::NAN }).collect()
            } else {
                vec![]
            };
            (v, Some(e), None)
        }
        Err(p) => {
            let msg = p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned());
            (vec![], Some(format!("the run panicked: {}", msg.unwrap_or_else(|| "(no message)".into()))), None)
        }
    }
}

/// `exec` on one thread when an FMU of `desc` declares `canBeInstantiatedOnlyOncePerProcess`
/// (its rows cannot run side by side; one at a time every row runs, whatever `--threads`).
pub(super) fn serialized(desc: &SystemDesc, exec: &Exec) -> Exec {
    let once = desc.instances.iter().any(|d| match &d.kind {
        crate::Kind::Fmu(p) => {
            torsion_fmu::Fmu::open(desc.resolve_file(p)).is_ok_and(|f| f.description().cs.only_once_per_process)
        }
        crate::Kind::Block(_) => false,
    });
    if once {
        Exec { threads: Some(1), ..*exec }
    } else {
        *exec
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
            .map_err(|e| StudyError::ThreadPool { threads: t, why: e.to_string() })
            .map(|pool| pool.install(work)),
    }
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
    run_rows(n, &serialized(&template.desc, exec), progress, |i| match row(i) {
        Ok((params, d)) => {
            let (metrics, error, ended) = run_metrics(&d, template.t_end, template, |_| {});
            Row { run: i, params, metrics, error, ended }
        }
        Err((params, e)) => Row { run: i, params, metrics: vec![], error: Some(e), ended: None },
    })
}
