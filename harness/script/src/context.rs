//! Per-script state shared by the API functions: output folder, script folder, the assertions and
//! metrics recorded so far, run counter, files written, the log and the progress bar.
//!
//! The runner runs one script at a time per thread; the state lives in a thread-local that the
//! runner installs for the duration of one script ([`Scope`]).

use crate::api::{err, Res};
use indicatif::ProgressBar;
use serde::Serialize;
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};
use torsion_core::output::Replace;

/// One assertion as recorded by an `assert_*` call.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Assertion {
    /// The message given by the script.
    pub text: String,
    /// The comparison held.
    pub passed: bool,
    /// Measured value (`NaN` is shown as `null` in JSON).
    pub value: f64,
    /// Comparison: `<`, `<=`, `>`, `>=`, `in`, `near`, `true`.
    pub op: String,
    /// Threshold(s): one limit, `[lo, hi]` for `in`, `[expected, tol]` for `near`, none for `true`.
    pub threshold: Vec<f64>,
    /// Line of the `assert_*` call in the script, 1-based (0 when unknown).
    pub line: usize,
    /// Column of the call, 1-based (0 when unknown).
    pub column: usize,
}

impl Assertion {
    /// `value op threshold`, e.g. `3.2 < 5`.
    pub fn comparison(&self) -> String {
        match (self.op.as_str(), self.threshold.as_slice()) {
            ("in", [lo, hi]) => format!("{} in [{lo}, {hi}]", fmt_num(self.value)),
            ("near", [e, tol]) => format!("|{} - {e}| <= {tol}", fmt_num(self.value)),
            ("true", _) => format!("{}", self.value != 0.0),
            (op, [x]) => format!("{} {op} {x}", fmt_num(self.value)),
            (op, t) => format!("{} {op} {t:?}", fmt_num(self.value)),
        }
    }
}

/// A key metric reported by `metric(name, value, unit)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metric {
    /// Name given by the script; a later `metric` of the same name replaces it.
    pub name: String,
    /// The value.
    pub value: f64,
    /// Unit as given, e.g. `s`, `%` (free text, may be empty).
    pub unit: String,
}

pub use torsion_core::fmt_num;

/// A run that an instance ended before its end time (`summary.json`: `ended`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EndedRun {
    /// The run's name (its CSV's stem).
    pub run: String,
    /// The instance that ended it.
    pub instance: String,
    /// The communication point the run ended at (s).
    pub time: f64,
    /// Why, in the instance's words.
    pub reason: String,
}

impl EndedRun {
    pub(crate) fn new(run: &str, e: &torsion_master::Ended) -> Self {
        EndedRun { run: run.to_string(), instance: e.instance.clone(), time: e.time, reason: e.reason.clone() }
    }
}

/// Limits on what one script and one `run` may do (the runner's [`crate::Limits`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RunLimits {
    pub max_steps: u64,
    pub max_values: u64,
    /// Wall time of the whole script.
    pub timeout: Duration,
    /// Bytes the script may write (CSV, SVG, FMU, log).
    pub max_output_bytes: u64,
    /// `run` calls (and other output files) of the script.
    pub max_runs: u64,
    /// Bytes of `log.txt` text.
    pub max_log_bytes: usize,
    /// Heap bytes the script may add (with a memory probe, [`set_memory_probe`]).
    pub max_memory: u64,
    /// Recorded assertions and metrics (each).
    pub max_records: usize,
}

impl Default for RunLimits {
    fn default() -> Self {
        let l = crate::runner::Limits::default();
        RunLimits {
            max_steps: l.max_steps,
            max_values: l.max_values,
            timeout: l.timeout,
            max_output_bytes: l.max_output_bytes,
            max_runs: l.max_runs,
            max_log_bytes: l.max_log_bytes,
            max_memory: l.max_memory,
            max_records: l.max_records,
        }
    }
}

/// Name of the manifest file the runner keeps in every folder it writes to: the files it wrote
/// there, one name a line. Only the files it lists are ever removed or overwritten
/// ([`torsion_core::output`]).
pub use torsion_core::output::MANIFEST;
pub(crate) use torsion_core::output::{read_manifest, write_manifest};

pub(crate) struct Ctx {
    pub script_dir: PathBuf,
    pub out_dir: PathBuf,
    pub assertions: Vec<Assertion>,
    pub metrics: Vec<Metric>,
    pub outputs: Vec<String>,
    pub log: String,
    pub log_truncated: bool,
    pub runs: usize,
    pub limits: RunLimits,
    pub bar: Option<ProgressBar>,
    pub show_progress: bool,
    /// Folders reads are confined to (canonical): the script's folder and `--allow-read` ones.
    pub read_roots: Vec<PathBuf>,
    /// When the script's wall time is up.
    pub deadline: Option<Instant>,
    /// Bytes written so far.
    pub written_bytes: u64,
    /// Output files written so far (runs, tables, figures, FMUs).
    pub files: u64,
    /// Files of the previous run listed in the manifest (may be overwritten).
    pub previous: Vec<String>,
    /// Runs an instance ended early.
    pub ended: Vec<EndedRun>,
}

impl Ctx {
    fn new(script_dir: &Path, out_dir: &Path, limits: RunLimits, show_progress: bool, allow_read: &[PathBuf]) -> Ctx {
        let mut read_roots: Vec<PathBuf> = std::iter::once(script_dir.to_path_buf())
            .chain(allow_read.iter().cloned())
            .filter_map(|p| p.canonicalize().ok())
            .collect();
        read_roots.dedup();
        Ctx {
            script_dir: script_dir.to_path_buf(),
            out_dir: out_dir.to_path_buf(),
            assertions: Vec::new(),
            metrics: Vec::new(),
            outputs: Vec::new(),
            log: String::new(),
            log_truncated: false,
            runs: 0,
            limits,
            bar: None,
            show_progress,
            read_roots,
            deadline: Instant::now().checked_add(limits.timeout),
            written_bytes: 0,
            files: 0,
            previous: read_manifest(out_dir),
            ended: Vec::new(),
        }
    }
}

thread_local! {
    static CTX: RefCell<Option<Ctx>> = const { RefCell::new(None) };
}

/// Installs a fresh context for one script; removes it (and gives it back) on [`Scope::finish`].
pub(crate) struct Scope;

impl Scope {
    pub fn new(
        script_dir: &Path,
        out_dir: &Path,
        limits: RunLimits,
        show_progress: bool,
        allow_read: &[PathBuf],
    ) -> Scope {
        start_memory(usize::try_from(limits.max_memory).unwrap_or(usize::MAX));
        CTX.with(|c| *c.borrow_mut() = Some(Ctx::new(script_dir, out_dir, limits, show_progress, allow_read)));
        Scope
    }
    pub fn finish(self) -> Option<Ctx> {
        let ctx = CTX.with(|c| c.borrow_mut().take());
        if let Some(b) = ctx.as_ref().and_then(|c| c.bar.as_ref()) {
            b.finish_and_clear();
        }
        ctx
    }
}

impl Drop for Scope {
    fn drop(&mut self) {
        CTX.with(|c| {
            if let Ok(mut c) = c.try_borrow_mut() {
                c.take();
            }
        });
    }
}

/// Run `f` on the current script context; outside the runner (e.g. plain engine use) a default
/// context in the system temp folder is created on first use.
pub(crate) fn with<R>(f: impl FnOnce(&mut Ctx) -> R) -> R {
    CTX.with(|c| {
        let mut c = c.borrow_mut();
        let ctx = c.get_or_insert_with(|| {
            let out = std::env::temp_dir().join("torsion-script");
            Ctx::new(Path::new("."), &out, RunLimits::default(), false, &[])
        });
        f(ctx)
    })
}

/// The process's heap counter (bytes in use), when the binary installs one
/// ([`set_memory_probe`]).
static MEMORY_PROBE: OnceLock<fn() -> usize> = OnceLock::new();
/// Heap bytes in use when the current script started.
static MEMORY_BASE: AtomicUsize = AtomicUsize::new(0);
/// Heap bytes the current script may add ([`crate::Limits::max_memory`]).
static MEMORY_MAX: AtomicUsize = AtomicUsize::new(usize::MAX);
/// Heap bytes added by the script when the memory limit stopped it.
static MEMORY_SEEN: AtomicUsize = AtomicUsize::new(0);

/// Install the process's heap counter `probe` (bytes currently allocated; the `torsion`
/// binary counts them in its global allocator). From then on every script is bounded by
/// [`crate::Limits::max_memory`]: the heap it adds is checked after every rhai operation,
/// and rhai's own per-value size limits are off (their check walks a whole array or map
/// after every change, so filling an array costs O(n²)). Without a probe (the library
/// used on its own) the per-value limits of [`crate::api::EngineLimits`] bound memory
/// instead. Only the first call has an effect.
pub fn set_memory_probe(probe: fn() -> usize) {
    let _ = MEMORY_PROBE.set(probe);
}

/// Whether a heap counter is installed ([`set_memory_probe`]).
pub(crate) fn has_memory_probe() -> bool {
    MEMORY_PROBE.get().is_some()
}

/// Start counting the heap of a script allowed to add `max` bytes.
fn start_memory(max: usize) {
    if let Some(p) = MEMORY_PROBE.get() {
        MEMORY_BASE.store(p(), Ordering::Relaxed);
        MEMORY_MAX.store(max, Ordering::Relaxed);
    }
}

/// The script has added more heap than its limit (checked by the engine's progress hook).
pub(crate) fn over_memory() -> bool {
    let Some(p) = MEMORY_PROBE.get() else { return false };
    let added = p().saturating_sub(MEMORY_BASE.load(Ordering::Relaxed));
    if added > MEMORY_MAX.load(Ordering::Relaxed) {
        MEMORY_SEEN.store(added, Ordering::Relaxed);
        return true;
    }
    false
}

/// The message of a script stopped by its memory limit of `max` bytes.
pub(crate) fn memory_message(max: u64) -> String {
    format!(
        "script exceeded the memory limit ({} bytes of heap added by the script, the limit is {max} bytes; `torsion run --max-memory BYTES` changes it) (stopped)",
        MEMORY_SEEN.load(Ordering::Relaxed)
    )
}

/// The script's wall time is up (checked by the engine's progress hook).
pub(crate) fn timed_out() -> bool {
    CTX.with(|c| {
        c.try_borrow().ok().is_some_and(|c| c.as_ref().and_then(|c| c.deadline).is_some_and(|d| Instant::now() >= d))
    })
}

/// The message of a script stopped by its time limit.
pub(crate) fn timeout_message(timeout: Duration) -> String {
    format!(
        "script exceeded the time limit ({} s of wall time; `torsion run --timeout SECONDS` changes it) (stopped)",
        fmt_num(timeout.as_secs_f64())
    )
}

/// An error when the script's wall time is up: for long native calls (e.g. a progress observer
/// of `run`) that the engine's progress hook does not see.
pub fn check_deadline() -> Res<()> {
    if timed_out() {
        let t = with(|c| c.limits.timeout);
        return err(timeout_message(t));
    }
    Ok(())
}

/// Before a writer creates `path` (a file directly in the script's output folder): refuse a
/// name this script already wrote (duplicate run, table or figure names are an error, the first
/// file is not overwritten), a file there that the runner did not write (not in the previous
/// manifest), and more output files than the limit; `what` names the writer in the message.
pub fn claim_output(path: &Path, what: &str) -> Res<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    with(|c| {
        let shown = path.display().to_string();
        if c.outputs.contains(&shown) {
            return err(format!(
                "{what}: this script already wrote {shown}; output names must be unique within a script (choose another name)"
            ));
        }
        let listed = c.previous.contains(&name);
        let replace = if listed { Replace::Regular } else { Replace::Nothing };
        if let Err(e) = torsion_core::output::check_target(path, replace) {
            return err(format!("{what}: {e}"));
        }
        if c.files >= c.limits.max_runs {
            return err(format!(
                "{what}: output limit: the script already wrote {} files (runs, tables, figures), the limit is {} (`torsion run --max-runs N` changes it)",
                c.files, c.limits.max_runs
            ));
        }
        if c.written_bytes >= c.limits.max_output_bytes {
            return err(budget_message(what, c.written_bytes, c.limits.max_output_bytes));
        }
        c.files += 1;
        Ok(())
    })
}

fn budget_message(what: &str, bytes: u64, max: u64) -> String {
    format!(
        "{what}: output limit: the script's files would total {bytes} bytes, more than the limit of {max} bytes (`torsion run --max-output BYTES` changes it)"
    )
}

/// After a writer wrote `bytes` bytes: count them against the script's output budget; over the
/// budget is an error (naming `what`, the total and the limit).
pub fn charge_output(bytes: u64, what: &str) -> Res<()> {
    with(|c| {
        c.written_bytes = c.written_bytes.saturating_add(bytes);
        if c.written_bytes > c.limits.max_output_bytes {
            return err(budget_message(what, c.written_bytes, c.limits.max_output_bytes));
        }
        Ok(())
    })
}

/// Append `text` and a line break to the script's log, up to the log limit (the rest is dropped
/// and one note says so).
pub(crate) fn push_log(text: &str) {
    with(|c| {
        if c.log_truncated {
            return;
        }
        let max = c.limits.max_log_bytes;
        if c.log.len() + text.len() < max {
            c.log.push_str(text);
            c.log.push('\n');
        } else {
            let mut cut = max.saturating_sub(c.log.len()).min(text.len());
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            c.log.push_str(&text[..cut]);
            c.log.push_str(&format!("\n[log truncated: the log limit is {max} bytes]\n"));
            c.log_truncated = true;
        }
    })
}

/// At most `max` characters of `s` (a note `...` marks the cut).
pub(crate) fn clip(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_string()
    } else {
        s.chars().take(max).collect::<String>() + "..."
    }
}

/// Largest file a script may read (`read_csv`, a `Table` file).
pub const MAX_READ_BYTES: u64 = torsion_core::output::MAX_READ_BYTES;

/// The file a script may read: `path` relative to the script's folder (or absolute), with
/// symlinks and `..` resolved, inside the script's folder or an `--allow-read` folder.
pub fn resolve_read(path: &str, what: &str) -> Res<PathBuf> {
    let (dir, roots) = with(|c| (c.script_dir.clone(), c.read_roots.clone()));
    let p = Path::new(path);
    let joined = if p.is_absolute() { p.to_path_buf() } else { dir.join(p) };
    let full =
        joined.canonicalize().or_else(|e| err(format!("{what}: cannot read '{path}' ({}): {e}", joined.display())))?;
    if roots.iter().any(|r| full.starts_with(r)) {
        // A FIFO or a device would block the script forever (the time limit cannot stop a read).
        let len = torsion_core::output::check_regular(&full)
            .or_else(|e| err(format!("{what}: cannot read '{path}' ({}): {e}", full.display())))?
            .len();
        if len > MAX_READ_BYTES {
            return err(format!(
                "{what}: '{path}' has {len} bytes, more than the read limit of {MAX_READ_BYTES} bytes per file"
            ));
        }
        return Ok(full);
    }
    let shown: Vec<String> = roots.iter().map(|r| r.display().to_string()).collect();
    err(format!(
        "{what}: '{path}' is {}, outside the folders scripts may read ({}); only files inside the script's folder may be read (`torsion run --allow-read DIR` allows another folder)",
        full.display(),
        if shown.is_empty() { "none".to_string() } else { shown.join(", ") }
    ))
}

/// Confine the file-valued structural arguments of a block (`file` of `Table`) to the
/// sandbox: each becomes the checked absolute path ([`resolve_read`]).
pub fn sandbox_args(name: &str, args: &mut torsion_blocks::Args) -> Res<()> {
    for (k, v) in args.iter_mut() {
        if let (true, torsion_blocks::Arg::Text(p)) = (k == "file", &*v) {
            let full = resolve_read(p, &format!("instance '{name}': structural argument '{k}'"))?;
            *v = torsion_blocks::Arg::Text(full.display().to_string());
        }
    }
    Ok(())
}

/// [`resolve_read`] for `what('path')` (the name other API functions use).
pub(crate) fn readable(path: &str, what: &str) -> Res<PathBuf> {
    resolve_read(path, &format!("{what}('{path}')"))
}
