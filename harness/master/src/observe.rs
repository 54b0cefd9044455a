//! Observers: read-only roles that see the system at communication points.
//!
//! An [`Observer`] is called with the consistent values at every
//! communication point `t_k` (after the communication-point phase, before
//! `do_step`). [`Recorder`] keeps chosen variables in memory columns;
//! [`StreamRecorder`] writes CSV rows as it goes (memory flat in the number of
//! steps). Both resolve their variable paths once, in [`Observer::attach`].

use crate::error::Error;
use crate::view::{SystemView, VarId};
use std::any::Any;
use std::io::Write;
use std::marker::PhantomData;
use std::path::Path;
use torsion_core::output::{OutFile, Replace};

/// Downcasting support for observers and manipulators held by a system.
pub trait AsAny: Any {
    /// `self` as `&dyn Any`, for `downcast_ref`.
    fn as_any(&self) -> &dyn Any;
    /// `self` as `&mut dyn Any`, for `downcast_mut`.
    fn as_any_mut(&mut self) -> &mut dyn Any;
    /// The box as `Box<dyn Any>`, for `downcast`.
    fn into_any(self: Box<Self>) -> Box<dyn Any>;
}

impl<T: Any> AsAny for T {
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
    fn into_any(self: Box<Self>) -> Box<dyn Any> {
        self
    }
}

/// A read-only role: sees the system at communication points.
pub trait Observer: AsAny + Send {
    /// Called once when added to a system: resolve paths to [`VarId`]s here.
    fn attach(&mut self, _sys: &SystemView<'_>) -> Result<(), Error> {
        Ok(())
    }
    /// The consistent values at communication point `k` (`t = t0 + k·h`).
    /// Called at the point current when the observer is added, then after every base step.
    fn observe(&mut self, k: u64, t: f64, sys: &SystemView<'_>) -> Result<(), Error>;
    /// A run call (`step`, `run_steps`, `run_until`) returned at point `k`
    /// (already observed). A run may continue from here.
    fn pause(&mut self, _k: u64, _t: f64, _sys: &SystemView<'_>) -> Result<(), Error> {
        Ok(())
    }
    /// The system was terminated at point `k` (already observed).
    fn finish(&mut self, _k: u64, _t: f64, _sys: &SystemView<'_>) -> Result<(), Error> {
        Ok(())
    }
}

/// Typed handle to an observer or manipulator owned by a system.
pub struct Handle<T> {
    pub(crate) slot: usize,
    pub(crate) sys: u64,
    _t: PhantomData<fn() -> T>,
}

impl<T> Handle<T> {
    pub(crate) fn new(slot: usize, sys: u64) -> Self {
        Handle { slot, sys, _t: PhantomData }
    }
}
impl<T> Clone for Handle<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Handle<T> {}
impl<T> std::fmt::Debug for Handle<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Handle(slot {}, system {})", self.slot, self.sys)
    }
}

/// An observer from a closure `|k, t, view| -> Result<(), Error>`.
pub struct FnObserver<F>(pub F);

impl<F> Observer for FnObserver<F>
where
    F: FnMut(u64, f64, &SystemView<'_>) -> Result<(), Error> + Send + 'static,
{
    fn observe(&mut self, k: u64, t: f64, sys: &SystemView<'_>) -> Result<(), Error> {
        (self.0)(k, t, sys)
    }
}

/// Column specification shared by the recorders.
#[derive(Debug, Clone, Default)]
struct Columns {
    every: u64,
    wanted: Vec<(String, String)>,
    ids: Vec<VarId>,
}

impl Columns {
    fn new() -> Self {
        Columns { every: 1, wanted: Vec::new(), ids: Vec::new() }
    }
    fn resolve(&mut self, sys: &SystemView<'_>) -> Result<(), Error> {
        if self.every == 0 {
            return Err(Error::Recorder { what: "decimation 'every' must be >= 1, got 0".into() });
        }
        let mut seen = std::collections::HashSet::with_capacity(self.wanted.len());
        for (_, alias) in &self.wanted {
            check_alias(alias, seen.get(alias.as_str()).copied().into_iter())?;
            seen.insert(alias.as_str());
        }
        self.ids = self.wanted.iter().map(|(p, _)| sys.resolve(p)).collect::<Result<_, _>>()?;
        Ok(())
    }
    /// Every recorded value finite, else [`Error::NonFinite`] (nothing is recorded).
    fn check(&self, sys: &SystemView<'_>) -> Result<(), Error> {
        self.ids.iter().try_for_each(|id| sys.checked(*id).map(|_| ()))
    }
    fn on_grid(&self, first: u64, k: u64) -> bool {
        k >= first && (k - first) % self.every == 0
    }
}

/// A column name must be non-empty, not `time`, without quotes or line breaks, and
/// differ from the `earlier` ones.
pub(crate) fn check_alias<'a>(alias: &str, mut earlier: impl Iterator<Item = &'a str>) -> Result<(), Error> {
    if alias.is_empty() || alias == "time" || alias.contains(['"', '\n', '\r']) {
        return Err(Error::Recorder {
            what: format!("alias '{alias}' is not allowed (empty, 'time', quotes or line breaks)"),
        });
    }
    if earlier.any(|a| a == alias) {
        return Err(Error::Recorder { what: format!("alias '{alias}' is used twice") });
    }
    Ok(())
}

fn csv_err(target: &str) -> impl Fn(csv::Error) -> Error + '_ {
    move |source| Error::Csv { target: target.to_string(), source }
}

fn write_header<W: Write>(w: &mut csv::Writer<W>, cols: &Columns, target: &str) -> Result<(), Error> {
    w.write_field("time").map_err(csv_err(target))?;
    for (_, alias) in &cols.wanted {
        w.write_field(alias).map_err(csv_err(target))?;
    }
    w.write_record(None::<&[u8]>).map_err(csv_err(target))
}

/// One CSV row; floats in shortest round-trip form (reading back gives the same `f64`).
fn write_row<W: Write>(
    w: &mut csv::Writer<W>,
    buf: &mut ryu::Buffer,
    t: f64,
    vals: impl Iterator<Item = f64>,
    target: &str,
) -> Result<(), Error> {
    w.write_field(buf.format(t)).map_err(csv_err(target))?;
    for x in vals {
        w.write_field(buf.format(x)).map_err(csv_err(target))?;
    }
    w.write_record(None::<&[u8]>).map_err(csv_err(target))
}

/// In-memory recorder of chosen variables.
///
/// Records every `n`-th communication point counted from the first one it
/// sees, plus the last point of every run call (that row is provisional and
/// replaced when the run continues, so segmenting a run does not change the
/// grid). After a system `restore` to an earlier step, rows at later steps are
/// dropped when recording resumes.
///
/// ```text
/// let rec = sys.add_observer(Recorder::new().every(10).record("plant.w_l", "w_l"))?;
/// sys.run_until(1.0)?;
/// let r = sys.observer(rec).unwrap();
/// r.series("w_l"); r.time(); r.write_csv("out.csv")?;
/// ```
#[derive(Debug, Clone)]
pub struct Recorder {
    cols: Columns,
    first: Option<u64>,
    time: Vec<f64>,
    ks: Vec<u64>,
    data: Vec<Vec<f64>>,
    provisional: bool,
    reserve: usize,
}

impl Default for Recorder {
    fn default() -> Self {
        Self::new()
    }
}

impl Recorder {
    /// A recorder of every base step with no columns yet.
    pub fn new() -> Self {
        Recorder {
            cols: Columns::new(),
            first: None,
            time: Vec::new(),
            ks: Vec::new(),
            data: Vec::new(),
            provisional: false,
            reserve: 0,
        }
    }
    /// Record every `n`-th base step (first and last points always included).
    pub fn every(mut self, n: u64) -> Self {
        self.cols.every = n;
        self
    }
    /// Record variable `path` (`instance.variable`) under column name `alias`.
    pub fn record(mut self, path: &str, alias: &str) -> Self {
        self.cols.wanted.push((path.to_string(), alias.to_string()));
        self
    }
    /// Reserve room for `rows` rows at attach (avoids reallocation while running).
    pub fn reserve(mut self, rows: usize) -> Self {
        self.reserve = rows;
        self
    }
    /// Column names in order (without `time`).
    pub fn aliases(&self) -> impl Iterator<Item = &str> {
        self.cols.wanted.iter().map(|(_, a)| a.as_str())
    }
    /// The recorded times.
    pub fn time(&self) -> &[f64] {
        &self.time
    }
    /// The base step counts of the recorded rows.
    pub fn steps(&self) -> &[u64] {
        &self.ks
    }
    /// The column recorded under `alias`.
    pub fn series(&self, alias: &str) -> Option<&[f64]> {
        let j = self.cols.wanted.iter().position(|(_, a)| a == alias)?;
        Some(&self.data[j])
    }
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }
    /// No rows recorded.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
    /// Write `time,<aliases...>` and all rows as CSV to a file, through
    /// [`torsion_core::output::OutFile`]: a new file, or one the folder's manifest lists.
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), Error> {
        let target = path.as_ref().display().to_string();
        let mut f = OutFile::create(path.as_ref(), Replace::Listed)?;
        self.write_csv_to(&mut f, &target)?;
        f.commit()?;
        Ok(())
    }
    /// Write the CSV to any writer; `target` names it in errors.
    pub fn write_csv_to<W: Write>(&self, w: W, target: &str) -> Result<(), Error> {
        let mut w = csv::Writer::from_writer(w);
        let mut buf = ryu::Buffer::new();
        write_header(&mut w, &self.cols, target)?;
        for r in 0..self.time.len() {
            write_row(&mut w, &mut buf, self.time[r], self.data.iter().map(|c| c[r]), target)?;
        }
        w.flush().map_err(|source| Error::Io { target: target.to_string(), source })
    }

    /// Append a row computed outside a [`System`](crate::System) — values in column order, e.g.
    /// by compiled code of the same description (`torsion_codegen::compiled`) — so that it is
    /// written by the same CSV writer. The caller keeps the grid: every `every`-th step from the
    /// first, and the last. Errors: a row of another width.
    pub fn push_row(&mut self, k: u64, t: f64, values: &[f64]) -> Result<(), Error> {
        if values.len() != self.cols.wanted.len() {
            return Err(Error::Recorder {
                what: format!("a row of {} values for {} columns", values.len(), self.cols.wanted.len()),
            });
        }
        if self.data.len() != values.len() {
            self.data = (0..values.len()).map(|_| Vec::with_capacity(self.reserve)).collect();
            self.time.reserve(self.reserve);
            self.ks.reserve(self.reserve);
        }
        self.time.push(t);
        self.ks.push(k);
        for (col, &x) in self.data.iter_mut().zip(values) {
            col.push(x);
        }
        Ok(())
    }

    /// [`Recorder::push_row`] for many rows at once: row `r` at `(ks[r], ts[r])` has its values
    /// at `rows[r * stride..r * stride + columns]`. Errors: a stride smaller than the columns, or
    /// too few values.
    pub fn push_rows(&mut self, ks: &[u64], ts: &[f64], rows: &[f64], stride: usize) -> Result<(), Error> {
        let (n, w) = (ks.len(), self.cols.wanted.len());
        if ts.len() != n || stride < w || rows.len() < n * stride {
            return Err(Error::Recorder {
                what: format!(
                    "{n} rows of stride {stride} for {w} columns ({} times, {} values)",
                    ts.len(),
                    rows.len()
                ),
            });
        }
        if self.data.len() != w {
            self.data = (0..w).map(|_| Vec::with_capacity(self.reserve)).collect();
            self.time.reserve(self.reserve);
            self.ks.reserve(self.reserve);
        }
        self.time.extend_from_slice(ts);
        self.ks.extend_from_slice(ks);
        for (c, col) in self.data.iter_mut().enumerate() {
            col.extend((0..n).map(|r| rows[r * stride + c]));
        }
        Ok(())
    }

    /// Append the row at `k`; false if a value in it is not finite.
    fn push(&mut self, k: u64, t: f64, sys: &SystemView<'_>) -> bool {
        self.time.push(t);
        self.ks.push(k);
        let mut ok = true;
        for (col, id) in self.data.iter_mut().zip(&self.cols.ids) {
            let x = sys.value(*id);
            ok &= x.is_finite();
            col.push(x);
        }
        ok
    }
    fn pop(&mut self) {
        self.time.pop();
        self.ks.pop();
        for col in &mut self.data {
            col.pop();
        }
    }
    fn mark_last(&mut self, k: u64, t: f64, sys: &SystemView<'_>) -> Result<(), Error> {
        if self.ks.last() != Some(&k) {
            if !self.push(k, t, sys) {
                self.pop();
                return self.cols.check(sys);
            }
            self.provisional = true;
        }
        Ok(())
    }
}

impl Observer for Recorder {
    fn attach(&mut self, sys: &SystemView<'_>) -> Result<(), Error> {
        self.cols.resolve(sys)?;
        // one allocation per column (`vec![v; n]` would clone `v` without its capacity)
        self.data = (0..self.cols.ids.len()).map(|_| Vec::with_capacity(self.reserve)).collect();
        self.time.reserve(self.reserve);
        self.ks.reserve(self.reserve);
        Ok(())
    }
    fn observe(&mut self, k: u64, t: f64, sys: &SystemView<'_>) -> Result<(), Error> {
        if self.provisional {
            self.pop();
            self.provisional = false;
        }
        while self.ks.last().is_some_and(|&last| last >= k) {
            self.pop();
        }
        let first = *self.first.get_or_insert(k);
        if k < first {
            self.first = Some(k);
        }
        if !self.cols.on_grid(self.first.unwrap_or(k), k) {
            // off the decimation grid: nothing recorded, but the values are looked at
            // every point, as the connections are (so the error names the right step)
            return self.cols.check(sys);
        }
        if !self.push(k, t, sys) {
            self.pop();
            self.cols.check(sys)?;
        }
        Ok(())
    }
    fn pause(&mut self, k: u64, t: f64, sys: &SystemView<'_>) -> Result<(), Error> {
        self.mark_last(k, t, sys)
    }
    fn finish(&mut self, k: u64, t: f64, sys: &SystemView<'_>) -> Result<(), Error> {
        self.mark_last(k, t, sys)?;
        self.provisional = false;
        Ok(())
    }
}

/// Streaming CSV recorder: writes `time,<aliases...>` at attach, then a row
/// every `n`-th communication point, to any [`std::io::Write`]. Memory does not
/// grow with the number of steps. The last observed point is written (if it
/// is off the decimation grid) by [`StreamRecorder::finish`],
/// [`StreamRecorder::into_inner`] or when the system is terminated. Rows are
/// never taken back: after a `restore`, rows continue from the restored time.
pub struct StreamRecorder<W: Write> {
    cols: Columns,
    first: Option<u64>,
    w: csv::Writer<W>,
    buf: ryu::Buffer,
    last: Vec<f64>,
    last_t: f64,
    last_k: Option<u64>,
    last_written: bool,
    target: String,
}

impl StreamRecorder<std::fs::File> {
    /// Stream into a new file at `path` (absent, or listed in its folder's manifest:
    /// [`torsion_core::output::check_target`]).
    pub fn to_file(path: impl AsRef<Path>) -> Result<Self, Error> {
        let target = path.as_ref().display().to_string();
        torsion_core::output::check_target(path.as_ref(), Replace::Listed)?;
        let f = std::fs::File::create(path.as_ref()).map_err(|source| Error::Io { target: target.clone(), source })?;
        Ok(Self::new(f).named(&target))
    }
}

impl<W: Write> StreamRecorder<W> {
    /// Stream into `w` (buffered internally).
    pub fn new(w: W) -> Self {
        StreamRecorder {
            cols: Columns::new(),
            first: None,
            w: csv::Writer::from_writer(w),
            buf: ryu::Buffer::new(),
            last: Vec::new(),
            last_t: 0.0,
            last_k: None,
            last_written: true,
            target: "stream".into(),
        }
    }
    /// Name used for the target in error messages.
    pub fn named(mut self, target: &str) -> Self {
        self.target = target.to_string();
        self
    }
    /// Write every `n`-th base step (first and last points always included).
    pub fn every(mut self, n: u64) -> Self {
        self.cols.every = n;
        self
    }
    /// Record variable `path` under column name `alias`.
    pub fn record(mut self, path: &str, alias: &str) -> Self {
        self.cols.wanted.push((path.to_string(), alias.to_string()));
        self
    }
    /// Write the last observed point if it is not written yet, and flush.
    pub fn finish(&mut self) -> Result<(), Error> {
        if !self.last_written {
            write_row(&mut self.w, &mut self.buf, self.last_t, self.last.iter().copied(), &self.target)?;
            self.last_written = true;
        }
        self.w.flush().map_err(|source| Error::Io { target: self.target.clone(), source })
    }
    /// [`StreamRecorder::finish`], then give back the writer.
    pub fn into_inner(mut self) -> Result<W, Error> {
        self.finish()?;
        let target = self.target.clone();
        self.w.into_inner().map_err(|e| Error::Io { target, source: e.into_error() })
    }
}

impl<W: Write + Send + 'static> Observer for StreamRecorder<W> {
    fn attach(&mut self, sys: &SystemView<'_>) -> Result<(), Error> {
        self.cols.resolve(sys)?;
        self.last = vec![0.0; self.cols.ids.len()];
        write_header(&mut self.w, &self.cols, &self.target)
    }
    fn observe(&mut self, k: u64, t: f64, sys: &SystemView<'_>) -> Result<(), Error> {
        let first = *self.first.get_or_insert(k);
        self.cols.check(sys)?;
        for (x, id) in self.last.iter_mut().zip(&self.cols.ids) {
            *x = sys.value(*id);
        }
        self.last_t = t;
        self.last_k = Some(k);
        self.last_written = false;
        if k < first || self.cols.on_grid(first, k) {
            write_row(&mut self.w, &mut self.buf, t, self.last.iter().copied(), &self.target)?;
            self.last_written = true;
        }
        Ok(())
    }
    fn finish(&mut self, _k: u64, _t: f64, _sys: &SystemView<'_>) -> Result<(), Error> {
        StreamRecorder::finish(self)
    }
}
