//! Per-run metrics, computed while the run streams ([`MetricsObserver`]).
//!
//! The observer samples the recorded aliases on the recorder's grid (every
//! `recording.every`-th communication point from the first, plus the last point of the
//! run), so its samples are exactly the rows a recorded run of the same description
//! writes. Window statistics are running sums; only an alias with a `step_info` metric
//! keeps its decimated series (for [`crate::metrics::step_info`], the one settling-time
//! definition), and only while its run is in flight.

use super::{Metric, MetricOptions, MetricSpec, StepField};
use crate::error::Error;
use crate::metrics::{self, StepOptions};
use crate::observe::Observer;
use crate::view::{SystemView, VarId};

/// Running statistics of one alias.
#[derive(Debug, Clone)]
struct Acc {
    id: Option<VarId>,
    path: String,
    n: u64,
    sum: f64,
    sum2: f64,
    min: f64,
    max: f64,
    max_abs: f64,
    at_limit: u64,
    last: f64,
    exceeded: bool,
    /// Decimated series `(t, y)` when a step metric needs it.
    series: Option<(Vec<f64>, Vec<f64>)>,
    /// The statistics some metric reads ([`MetricsObserver::for_metrics`]; all by default).
    need: Need,
}

/// Which running statistics of an alias are kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Need {
    sums: bool,
    min_max: bool,
    max_abs: bool,
    limit: bool,
}

impl Need {
    const ALL: Need = Need { sums: true, min_max: true, max_abs: true, limit: true };
    const NONE: Need = Need { sums: false, min_max: false, max_abs: false, limit: false };
}

/// The streaming metrics of one run (module doc).
#[derive(Debug, Clone)]
pub struct MetricsObserver {
    accs: Vec<Acc>,
    every: u64,
    first: Option<u64>,
    last_k: Option<u64>,
    window: Option<(f64, f64)>,
    limit: Option<f64>,
    tol: f64,
    bound: f64,
}

impl MetricsObserver {
    /// Observer of `paths` (one per alias in use), sampled every `every` points;
    /// `keep[j]`: keep the series of alias `j`, with room for `rows` samples.
    pub fn new(paths: &[String], keep: &[bool], every: u64, o: &MetricOptions, rows: usize) -> Self {
        let accs = paths
            .iter()
            .zip(keep)
            .map(|(p, &k)| Acc {
                id: None,
                path: p.clone(),
                n: 0,
                sum: 0.0,
                sum2: 0.0,
                min: f64::INFINITY,
                max: f64::NEG_INFINITY,
                max_abs: 0.0,
                at_limit: 0,
                last: f64::NAN,
                exceeded: false,
                series: k.then(|| (Vec::with_capacity(rows), Vec::with_capacity(rows))),
                need: Need::ALL,
            })
            .collect();
        MetricsObserver {
            accs,
            every: every.max(1),
            first: None,
            last_k: None,
            window: o.window,
            limit: o.limit,
            tol: o.tol,
            bound: o.bound,
        }
    }

    /// Keep only the statistics that `specs` read (`alias_index[j]`: the path of spec `j`); the
    /// values of those metrics are the same, the others are not computed.
    pub fn for_metrics(mut self, specs: &[MetricSpec], alias_index: &[usize]) -> Self {
        self.accs.iter_mut().for_each(|a| a.need = Need::NONE);
        for (s, &j) in specs.iter().zip(alias_index) {
            let Some(a) = self.accs.get_mut(j) else { continue };
            match s.metric {
                Metric::Mean | Metric::Rms | Metric::Std => a.need.sums = true,
                Metric::PeakToPeak | Metric::Min | Metric::Max => a.need.min_max = true,
                Metric::MaxAbs => a.need.max_abs = true,
                Metric::FracAtLimit => a.need.limit = true,
                Metric::Step(_) | Metric::Final | Metric::Diverged => {}
            }
        }
        self
    }

    /// The recorded paths it samples, in the order of [`MetricsObserver::push_row`]'s values.
    pub fn paths(&self) -> impl Iterator<Item = &str> {
        self.accs.iter().map(|a| a.path.as_str())
    }

    /// Sample a row computed outside a [`crate::System`] (the generated code of the description,
    /// `torsion_codegen::compiled`): `values[j]` of path `j` of [`MetricsObserver::paths`]. The
    /// caller keeps the grid (every `every`-th point from the first, and the last) and has checked
    /// the values finite. Errors: a row of another width.
    pub fn push_row(&mut self, k: u64, t: f64, values: &[f64]) -> Result<(), Error> {
        if values.len() != self.accs.len() {
            return Err(Error::Recorder {
                what: format!("a row of {} values for {} metric paths", values.len(), self.accs.len()),
            });
        }
        self.sample_with(k, t, |j, _| Ok(values[j]))
    }

    /// [`MetricsObserver::push_row`] for many rows at once: row `r` at `(ks[r], ts[r])` has the
    /// value of path `j` at `rows[r * stride + cols[j]]` (one alias after the other: the same
    /// sums, in the same order, as row by row).
    pub fn push_rows(
        &mut self,
        ks: &[u64],
        ts: &[f64],
        rows: &[f64],
        stride: usize,
        cols: &[usize],
    ) -> Result<(), Error> {
        let n = ks.len();
        if ts.len() != n
            || cols.len() != self.accs.len()
            || cols.iter().any(|&c| c >= stride)
            || rows.len() < n * stride
        {
            return Err(Error::Recorder {
                what: format!(
                    "{n} rows of {} values for {} metric paths ({} times, {} values)",
                    cols.len(),
                    self.accs.len(),
                    ts.len(),
                    rows.len()
                ),
            });
        }
        let Some(&last) = ks.last() else { return Ok(()) };
        self.last_k = Some(last);
        // the rows inside the window, once for every alias
        let (lo, hi) = match self.window {
            None => (0, n),
            Some((t0, t1)) => {
                let eps = 1e-9 * t1.abs().max(1e-9);
                let lo = ts.iter().position(|&t| t >= t0 - eps).unwrap_or(n);
                let hi = lo + ts[lo..].iter().take_while(|&&t| t <= t1 + eps).count();
                (lo, hi)
            }
        };
        let (bound, limit, tol) = (self.bound, self.limit, self.tol);
        for (a, &c) in self.accs.iter_mut().zip(cols) {
            let col = rows[c..].iter().step_by(stride).take(n);
            let win = || col.clone().skip(lo).take(hi - lo);
            if bound < f64::INFINITY {
                a.exceeded |= col.clone().any(|y| y.abs() > bound);
            }
            a.last = rows[(n - 1) * stride + c];
            if let Some((st, sy)) = &mut a.series {
                st.extend_from_slice(ts);
                sy.extend(col.clone());
            }
            a.n += (hi - lo) as u64;
            if a.need.sums {
                for &y in win() {
                    a.sum += y;
                    a.sum2 += y * y;
                }
            }
            if a.need.min_max {
                for &y in win() {
                    a.min = a.min.min(y);
                    a.max = a.max.max(y);
                }
            }
            if a.need.max_abs {
                a.max_abs = win().fold(a.max_abs, |m, y| m.max(y.abs()));
            }
            if let Some(l) = limit.filter(|_| a.need.limit) {
                a.at_limit += win().filter(|y| y.abs() >= l - tol).count() as u64;
            }
        }
        Ok(())
    }

    fn sample(&mut self, k: u64, t: f64, sys: &SystemView<'_>) -> Result<(), Error> {
        self.sample_with(k, t, |_, a| {
            let id = a.id.ok_or_else(|| Error::Recorder { what: "metrics observed before attach".into() })?;
            sys.checked(id)
        })
    }

    fn sample_with(
        &mut self,
        k: u64,
        t: f64,
        mut value: impl FnMut(usize, &Acc) -> Result<f64, Error>,
    ) -> Result<(), Error> {
        self.last_k = Some(k);
        let in_window = match self.window {
            None => true,
            Some((t0, t1)) => {
                let eps = 1e-9 * t1.abs().max(1e-9);
                t >= t0 - eps && t <= t1 + eps
            }
        };
        for (j, a) in self.accs.iter_mut().enumerate() {
            let y = value(j, a)?;
            if y.abs() > self.bound {
                a.exceeded = true;
            }
            a.last = y;
            if let Some((ts, ys)) = &mut a.series {
                ts.push(t);
                ys.push(y);
            }
            if in_window {
                a.n += 1;
                if a.need.sums {
                    a.sum += y;
                    a.sum2 += y * y;
                }
                if a.need.min_max {
                    a.min = a.min.min(y);
                    a.max = a.max.max(y);
                }
                if a.need.max_abs {
                    a.max_abs = a.max_abs.max(y.abs());
                }
                if let Some(l) = self.limit.filter(|_| a.need.limit) {
                    a.at_limit += u64::from(y.abs() >= l - self.tol);
                }
            }
        }
        Ok(())
    }

    /// The values of `specs` (`alias_index[j]` = the accumulator of spec `j`); a metric
    /// that cannot be computed (empty window, no step) is an error naming it.
    pub fn values(&self, specs: &[MetricSpec], alias_index: &[usize], step: &StepOptions) -> Result<Vec<f64>, String> {
        let mut out = Vec::with_capacity(specs.len());
        let mut infos: Vec<Option<metrics::StepInfo>> = vec![None; self.accs.len()];
        for (s, &j) in specs.iter().zip(alias_index) {
            let a = &self.accs[j];
            let empty = || format!("{}.{}: no sample in the window", s.alias, s.metric.name());
            let need = |ok: bool| if ok { Ok(()) } else { Err(empty()) };
            let v = match s.metric {
                Metric::Step(f) => {
                    if infos[j].is_none() {
                        let (t, y) = a.series.as_ref().expect("a step metric keeps the series");
                        let info = metrics::step_info(t, y, step).map_err(|e| format!("{}: {e}", s.alias))?;
                        infos[j] = Some(info);
                    }
                    let i = infos[j].expect("computed above");
                    match f {
                        StepField::Overshoot => i.overshoot,
                        StepField::Undershoot => i.undershoot,
                        StepField::SettlingTime => i.settling_time,
                        StepField::RiseTime => i.rise_time,
                        StepField::Peak => i.peak,
                        StepField::PeakTime => i.peak_time,
                        StepField::SteadyState => i.steady_state,
                        StepField::SettlingMin => i.settling_min,
                        StepField::SettlingMax => i.settling_max,
                        StepField::SsError => i.ss_error,
                        StepField::Settled => f64::from(u8::from(i.settled)),
                    }
                }
                Metric::Mean => {
                    need(a.n > 0)?;
                    a.sum / a.n as f64
                }
                Metric::Rms => {
                    need(a.n > 0)?;
                    (a.sum2 / a.n as f64).sqrt()
                }
                Metric::Std => {
                    need(a.n > 0)?;
                    let m = a.sum / a.n as f64;
                    (a.sum2 / a.n as f64 - m * m).max(0.0).sqrt()
                }
                Metric::PeakToPeak => {
                    need(a.n > 0)?;
                    a.max - a.min
                }
                Metric::Min => {
                    need(a.n > 0)?;
                    a.min
                }
                Metric::Max => {
                    need(a.n > 0)?;
                    a.max
                }
                Metric::MaxAbs => {
                    need(a.n > 0)?;
                    a.max_abs
                }
                Metric::FracAtLimit => {
                    need(a.n > 0)?;
                    a.at_limit as f64 / a.n as f64
                }
                Metric::Final => a.last,
                Metric::Diverged => f64::from(u8::from(a.exceeded)),
            };
            out.push(v);
        }
        Ok(out)
    }
}

impl Observer for MetricsObserver {
    fn attach(&mut self, sys: &SystemView<'_>) -> Result<(), Error> {
        for a in &mut self.accs {
            a.id = Some(sys.resolve(&a.path)?);
        }
        Ok(())
    }
    fn observe(&mut self, k: u64, t: f64, sys: &SystemView<'_>) -> Result<(), Error> {
        let first = *self.first.get_or_insert(k);
        if (k - first) % self.every == 0 {
            self.sample(k, t, sys)?;
        }
        Ok(())
    }
    fn pause(&mut self, k: u64, t: f64, sys: &SystemView<'_>) -> Result<(), Error> {
        // the last point of the run, as the recorder's last row
        if self.last_k != Some(k) {
            self.sample(k, t, sys)?;
        }
        Ok(())
    }
}
