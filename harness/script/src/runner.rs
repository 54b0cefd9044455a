//! The experiment runner: collects `*.rhai` scripts, runs each in a fresh sandboxed engine with
//! its own output folder `DIR/<stem>/`, and reports.
//!
//! A script **passes** when it runs to the end, records at least one assertion and every
//! assertion holds; it **fails** when an assertion fails (or it asserts nothing); it is an
//! **error** when it does not compile or stops with a runtime error (reported as
//! `file:line:column: message`). [`run_all`] writes `DIR/summary.json`; [`Summary::table`] is
//! the text the CLI prints.

use crate::api::{self, EngineLimits};
use crate::context::{self, fmt_num, Assertion, Metric, RunLimits, Scope, MANIFEST};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use thiserror::Error;
use torsion_core::output::Replace;

/// Sandbox limits of one script (each hit stops that script with its place and the limit's name;
/// the next script still runs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The rhai engine's limits (operations, call depth, string, array and map sizes).
    pub engine: EngineLimits,
    /// Base steps of one `run`.
    pub max_steps: u64,
    /// Recorded values (rows × columns) of one `run`.
    pub max_values: u64,
    /// Wall time of one script (`torsion run --timeout`).
    pub timeout: Duration,
    /// Bytes one script may write: CSV, SVG, FMU files (`torsion run --max-output`).
    pub max_output_bytes: u64,
    /// Output files (runs, tables, figures, FMUs) of one script (`torsion run --max-runs`).
    pub max_runs: u64,
    /// Bytes of `log.txt` text kept (`print`, `debug`); the rest is dropped with a note.
    pub max_log_bytes: usize,
    /// Heap bytes one script may add (`torsion run --max-memory`); enforced when the
    /// process counts its heap ([`crate::set_memory_probe`]).
    pub max_memory: u64,
    /// Assertions, and key metrics, one script may record (each).
    pub max_records: usize,
}

/// Default wall-time limit of one script (s).
pub const DEFAULT_TIMEOUT_S: u64 = 300;
/// Default output budget of one script (bytes): 2 GiB.
pub const DEFAULT_MAX_OUTPUT: u64 = 2 << 30;
/// Default number of output files of one script.
pub const DEFAULT_MAX_RUNS: u64 = 10_000;
/// Default heap one script may add (bytes): 2 GiB.
pub const DEFAULT_MAX_MEMORY: u64 = 2 << 30;

impl Default for Limits {
    fn default() -> Self {
        Limits {
            engine: EngineLimits::default(),
            max_steps: 20_000_000,
            max_values: 20_000_000,
            timeout: Duration::from_secs(DEFAULT_TIMEOUT_S),
            max_output_bytes: DEFAULT_MAX_OUTPUT,
            max_runs: DEFAULT_MAX_RUNS,
            max_log_bytes: 1 << 20,
            max_memory: DEFAULT_MAX_MEMORY,
            max_records: 100_000,
        }
    }
}

impl Limits {
    fn run_limits(&self) -> RunLimits {
        RunLimits {
            max_steps: self.max_steps,
            max_values: self.max_values,
            timeout: self.timeout,
            max_output_bytes: self.max_output_bytes,
            max_runs: self.max_runs,
            max_log_bytes: self.max_log_bytes,
            max_memory: self.max_memory,
            max_records: self.max_records,
        }
    }
}

/// What to run.
#[derive(Debug, Clone)]
pub struct RunnerOptions {
    /// Script files or folders (folders: every `*.rhai` below, sorted).
    pub paths: Vec<PathBuf>,
    /// Output folder.
    pub out: PathBuf,
    /// Keep scripts whose file name contains this text.
    pub filter: Option<String>,
    /// Sandbox limits of each script.
    pub limits: Limits,
    /// Show progress bars (on a terminal).
    pub progress: bool,
    /// Folders scripts may read besides their own (`torsion run --allow-read`).
    pub allow_read: Vec<PathBuf>,
}

/// Outcome of one script (module doc); JSON `"pass"`, `"fail"`, `"error"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Ran to the end, asserted something, every assertion held.
    Pass,
    /// Ran to the end, but an assertion failed or it asserted nothing.
    Fail,
    /// Did not compile, stopped with a runtime error or a limit, or its outputs could not be written.
    Error,
}

/// A compile or runtime error with its place in the script.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScriptError {
    /// Line in the script, 1-based; 0 when the error has no place (unreadable file, outputs).
    pub line: usize,
    /// Column, 1-based; 0 when the error has no place.
    pub column: usize,
    /// The message, with the limit's name or the call chain where there is one.
    pub message: String,
}

/// The outcome of one script.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScriptReport {
    /// Path of the script as given.
    pub script: String,
    /// Name of its output folder: the file stem, with `_2`, `_3`, ... when stems repeat.
    pub stem: String,
    /// Pass, fail or error.
    pub status: Status,
    /// Wall time of the script (s).
    pub wall_s: f64,
    /// The error that stopped it, or why a script that ran to the end fails (it asserted nothing).
    pub error: Option<ScriptError>,
    /// Key metrics reported by `metric`, in order.
    pub metrics: Vec<Metric>,
    /// Assertions recorded, in order.
    pub assertions: Vec<Assertion>,
    /// Paths of the files the script wrote (runs, tables, figures, FMUs, descriptions).
    pub outputs: Vec<String>,
    /// The runs an instance (an FMU) ended before their end time; JSON `ended`, left out when none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub ended: Vec<context::EndedRun>,
}

impl ScriptReport {
    /// Number of assertions that held.
    pub fn passed_assertions(&self) -> usize {
        self.assertions.iter().filter(|a| a.passed).count()
    }
    /// Number of assertions that failed.
    pub fn failed_assertions(&self) -> usize {
        self.assertions.len() - self.passed_assertions()
    }
}

/// All scripts of one runner call.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// One report per script, in run order.
    pub scripts: Vec<ScriptReport>,
    /// Scripts with status pass.
    pub passed: usize,
    /// Scripts with status fail or error.
    pub failed: usize,
}

/// An error of the runner itself (not of a script): nothing to run, or the output folder.
#[derive(Debug, Error)]
pub enum RunnerError {
    /// A script path that is neither a file nor a folder.
    #[error("{path}: no such script file or folder")]
    NotFound {
        /// The path as given.
        path: String,
    },
    /// Reading a folder or writing `summary.json` or the manifest failed.
    #[error("{path}: {source}")]
    Io {
        /// The folder or file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The paths (after the filter) hold no script.
    #[error("no *.rhai scripts found in {paths}{filter}")]
    NoScripts {
        /// The paths searched, comma-separated.
        paths: String,
        /// ` matching '<filter>'`, or empty without a filter.
        filter: String,
    },
    /// `summary.json` could not be serialized.
    #[error("writing {path}: {source}")]
    Json {
        /// Path of `summary.json`.
        path: String,
        /// The underlying error.
        source: serde_json::Error,
    },
    /// An output folder that contains a script's folder or an `--allow-read` folder.
    #[error("--out {out}: {why}; choose an output folder outside the scripts' folders and the data they read")]
    OutContainsInputs {
        /// The `--out` folder as given.
        out: String,
        /// Which folder it contains.
        why: String,
    },
    /// An output file or folder that is not ours to write ([`torsion_core::output`]).
    #[error(transparent)]
    Output(#[from] torsion_core::output::OutputError),
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> RunnerError + '_ {
    move |source| RunnerError::Io { path: path.display().to_string(), source }
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), RunnerError> {
    let mut entries: Vec<PathBuf> =
        std::fs::read_dir(dir).map_err(io(dir))?.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk(&p, out)?;
        } else if p.extension().is_some_and(|e| e == "rhai") {
            out.push(p);
        }
    }
    Ok(())
}

/// The scripts named by `paths` (files as given, folders searched for `*.rhai`), filtered by
/// file name, in order.
pub fn collect_scripts(paths: &[PathBuf], filter: Option<&str>) -> Result<Vec<PathBuf>, RunnerError> {
    let mut all = Vec::new();
    for p in paths {
        if p.is_dir() {
            walk(p, &mut all)?;
        } else if p.is_file() {
            all.push(p.clone());
        } else if let Err(source) = p.metadata().and_then(|_| torsion_core::output::check_regular(p)) {
            if source.kind() != std::io::ErrorKind::NotFound {
                return Err(RunnerError::Io { path: p.display().to_string(), source });
            }
            return Err(RunnerError::NotFound { path: p.display().to_string() });
        } else {
            return Err(RunnerError::NotFound { path: p.display().to_string() });
        }
    }
    if let Some(f) = filter {
        all.retain(|p| p.file_name().is_some_and(|n| n.to_string_lossy().contains(f)));
    }
    if all.is_empty() {
        return Err(RunnerError::NoScripts {
            paths: paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
            filter: filter.map_or(String::new(), |f| format!(" matching '{f}'")),
        });
    }
    Ok(all)
}

fn stem_of(path: &Path) -> String {
    path.file_stem().map_or_else(|| "script".into(), |s| s.to_string_lossy().into_owned())
}

fn runtime_error(e: &rhai::EvalAltResult, limits: &Limits) -> ScriptError {
    // Report the innermost place (inside script-defined functions), with the call chain.
    let mut calls = Vec::new();
    let mut e = e;
    while let rhai::EvalAltResult::ErrorInFunctionCall(name, _, inner, pos) = e {
        let f = if name.starts_with("anon$") { "a closure".to_string() } else { format!("'{name}'") };
        calls.push(format!("in {f} called at line {}", pos.line().unwrap_or(0)));
        e = inner;
    }
    let pos = e.position();
    let mut message = match e {
        rhai::EvalAltResult::ErrorTooManyOperations(_) => format!(
            "script exceeded the operation limit ({} operations): a runaway loop? (stopped)",
            limits.engine.max_operations
        ),
        rhai::EvalAltResult::ErrorStackOverflow(_) => {
            format!(
                "script exceeded the call depth limit ({}): runaway recursion? (stopped)",
                limits.engine.max_call_levels
            )
        }
        rhai::EvalAltResult::ErrorTerminated(why, _) if why.to_string() == "memory limit" => {
            context::memory_message(limits.max_memory)
        }
        rhai::EvalAltResult::ErrorTerminated(..) => context::timeout_message(limits.timeout),
        rhai::EvalAltResult::ErrorDataTooLarge(what, _) => {
            let l = &limits.engine;
            let (name, max) = match what.as_str() {
                "Length of string" => ("string size limit", format!("{} bytes", l.max_string_size)),
                "Size of object map" => ("map size limit", format!("{} entries", l.max_map_size)),
                _ => ("array size limit", format!("{} items, nested ones included", l.max_array_size)),
            };
            format!("script exceeded the {name} ({max}): {what} too large (stopped)")
        }
        rhai::EvalAltResult::ErrorRuntime(v, _) if !v.is_unit() => v.to_string(),
        _ => {
            let text = e.to_string();
            let suffix = format!(" ({pos})");
            text.strip_suffix(&suffix).map_or(text.clone(), str::to_string)
        }
    };
    for c in calls.iter().rev() {
        message.push_str(&format!(" ({c})"));
    }
    let message = torsion_core::shorten_long_numbers(&message);
    ScriptError { line: pos.line().unwrap_or(0), column: pos.position().unwrap_or(0), message }
}

/// Remove the outputs of an earlier run in `dir`: only the files its manifest lists (the runner
/// wrote them), never anything else.
fn clear_outputs(dir: &Path) {
    for name in context::read_manifest(dir) {
        let p = dir.join(&name);
        if p.symlink_metadata().is_ok_and(|m| m.is_file()) {
            let _ = std::fs::remove_file(&p);
        }
    }
}

/// The folder a script's relative reads are resolved against (`.` for a bare file name).
fn script_folder(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Run one script with output folder `out_dir` (created). The files an earlier run wrote there
/// (listed in its manifest `.torsion-manifest`) are removed first, so the folder shows this run
/// only; other files are left alone and never overwritten.
pub fn run_script(path: &Path, out_dir: &Path, limits: &Limits, progress: bool) -> ScriptReport {
    run_script_with(path, out_dir, limits, progress, &[])
}

/// [`run_script`] with extra folders the script may read (`--allow-read`).
pub fn run_script_with(
    path: &Path,
    out_dir: &Path,
    limits: &Limits,
    progress: bool,
    allow_read: &[PathBuf],
) -> ScriptReport {
    let start = Instant::now();
    if let Ok(m) = out_dir.symlink_metadata() {
        if !m.is_dir() {
            let e = torsion_core::output::own_dir(out_dir).err().map(|e| e.to_string()).unwrap_or_default();
            return ScriptReport {
                script: path.display().to_string(),
                stem: out_dir.file_name().map_or_else(|| stem_of(path), |s| s.to_string_lossy().into_owned()),
                status: Status::Error,
                wall_s: 0.0,
                error: Some(ScriptError { line: 0, column: 0, message: format!("output folder: {e}") }),
                metrics: Vec::new(),
                assertions: Vec::new(),
                outputs: Vec::new(),
                ended: Vec::new(),
            };
        }
    }
    clear_outputs(out_dir);
    let scope = Scope::new(&script_folder(path), out_dir, limits.run_limits(), progress, allow_read);
    let error = match torsion_core::output::read_text_bounded(path, torsion_core::output::MAX_READ_BYTES) {
        Err(e) => Some(ScriptError { line: 0, column: 0, message: format!("cannot read the script: {e}") }),
        Ok(text) => {
            let engine = api::engine(&limits.engine);
            match engine.compile(&text) {
                Err(e) => Some(ScriptError {
                    line: e.position().line().unwrap_or(0),
                    column: e.position().position().unwrap_or(0),
                    message: format!("syntax error: {}", e.err_type()),
                }),
                Ok(ast) => {
                    let _ = torsion_core::output::own_dir(out_dir);
                    engine.run_ast(&ast).err().map(|e| runtime_error(&e, limits))
                }
            }
        }
    };
    let ctx = scope.finish();
    let (assertions, metrics, outputs, log, ended) =
        ctx.map_or_else(Default::default, |c| (c.assertions, c.metrics, c.outputs, c.log, c.ended));
    let mut error = error;
    let mut written: Vec<String> =
        outputs.iter().filter_map(|p| Path::new(p).file_name().map(|n| n.to_string_lossy().into_owned())).collect();
    if !log.is_empty() {
        let p = out_dir.join("log.txt");
        match torsion_core::output::write_bytes(&p, Replace::Listed, log.as_bytes()) {
            Ok(_) => written.push("log.txt".into()),
            Err(e) => {
                error.get_or_insert(ScriptError { line: 0, column: 0, message: e.to_string() });
            }
        }
    }
    if out_dir.is_dir() {
        if let Err(e) = context::write_manifest(out_dir, &written) {
            error.get_or_insert(ScriptError {
                line: 0,
                column: 0,
                message: format!("cannot write {}: {e}", out_dir.join(MANIFEST).display()),
            });
        }
    }
    let status = if error.is_some() {
        Status::Error
    } else if assertions.is_empty() {
        error = Some(ScriptError {
            line: 0,
            column: 0,
            message: "the script asserts nothing (use assert_lt, assert_true, ...)".into(),
        });
        Status::Fail
    } else if assertions.iter().all(|a| a.passed) {
        Status::Pass
    } else {
        Status::Fail
    };
    ScriptReport {
        script: path.display().to_string(),
        stem: out_dir.file_name().map_or_else(|| stem_of(path), |s| s.to_string_lossy().into_owned()),
        status,
        wall_s: start.elapsed().as_secs_f64(),
        error,
        metrics,
        assertions,
        outputs,
        ended,
    }
}

/// Refuse an output folder that holds a script's folder or a folder scripts read.
fn check_out(out: &Path, scripts: &[PathBuf], allow_read: &[PathBuf]) -> Result<(), RunnerError> {
    let Ok(o) = out.canonicalize() else { return Ok(()) };
    let dirs = scripts
        .iter()
        .map(|s| (script_folder(s), "the folder of script"))
        .chain(allow_read.iter().map(|d| (d.clone(), "the --allow-read folder")));
    for (d, what) in dirs {
        if let Ok(c) = d.canonicalize() {
            if c.starts_with(&o) {
                return Err(RunnerError::OutContainsInputs {
                    out: out.display().to_string(),
                    why: format!("it contains {what} {} (the runner writes and cleans there)", d.display()),
                });
            }
        }
    }
    Ok(())
}

/// Run every script of `opts`, write `out/summary.json`, return the summary.
pub fn run_all(opts: &RunnerOptions) -> Result<Summary, RunnerError> {
    let scripts = collect_scripts(&opts.paths, opts.filter.as_deref())?;
    check_out(&opts.out, &scripts, &opts.allow_read)?;
    torsion_core::output::output_dir(&opts.out)?;
    check_out(&opts.out, &scripts, &opts.allow_read)?;
    let path = opts.out.join("summary.json");
    torsion_core::output::check_target(&path, Replace::Listed)?;
    let bar = if opts.progress && scripts.len() > 1 {
        let b = indicatif::ProgressBar::new(scripts.len() as u64);
        if let Ok(st) = indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {elapsed} {msg}") {
            b.set_style(st.progress_chars("=> "));
        }
        Some(b)
    } else {
        None
    };
    let mut used: Vec<String> = Vec::new();
    let mut reports = Vec::new();
    for s in &scripts {
        let mut stem = stem_of(s);
        let base = stem.clone();
        let mut k = 2;
        while used.contains(&stem) {
            stem = format!("{base}_{k}");
            k += 1;
        }
        used.push(stem.clone());
        if let Some(b) = &bar {
            b.set_message(s.display().to_string());
        }
        reports.push(run_script_with(s, &opts.out.join(&stem), &opts.limits, opts.progress, &opts.allow_read));
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let passed = reports.iter().filter(|r| r.status == Status::Pass).count();
    let summary = Summary { failed: reports.len() - passed, passed, scripts: reports };
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|source| RunnerError::Json { path: path.display().to_string(), source })?;
    torsion_core::output::write_bytes(&path, Replace::Listed, json.as_bytes())?;
    context::write_manifest(&opts.out, &["summary.json".to_string()])?;
    Ok(summary)
}

impl Summary {
    /// Every script passed.
    pub fn success(&self) -> bool {
        self.failed == 0
    }

    /// The runner's report: table, failures and errors, closing line `N passed, M failed`.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let w = self.scripts.iter().map(|r| r.script.len()).max().unwrap_or(6).max(6);
        let _ = writeln!(out, "{:<w$}  {:<6}  {:>9}  {:>8}  key metrics", "script", "status", "asserts", "wall [s]");
        for r in &self.scripts {
            let status = match r.status {
                Status::Pass => "pass",
                Status::Fail => "FAIL",
                Status::Error => "ERROR",
            };
            let asserts = format!("{}/{}", r.passed_assertions(), r.assertions.len());
            let mut metrics = r
                .metrics
                .iter()
                .map(|m| {
                    if m.unit.is_empty() {
                        format!("{}={}", m.name, fmt_num(m.value))
                    } else {
                        format!("{}={} {}", m.name, fmt_num(m.value), m.unit)
                    }
                })
                .collect::<Vec<_>>()
                .join(", ");
            if metrics.chars().count() > 100 {
                metrics = metrics.chars().take(97).collect::<String>() + "...";
            }
            let _ = writeln!(out, "{:<w$}  {:<6}  {:>9}  {:>8.2}  {metrics}", r.script, status, asserts, r.wall_s);
        }
        let mut problems = String::new();
        for r in &self.scripts {
            for a in r.assertions.iter().filter(|a| !a.passed) {
                let _ = writeln!(
                    problems,
                    "{}:{}:{}: assertion failed: {}: {}",
                    r.script,
                    a.line,
                    a.column,
                    a.text,
                    a.comparison()
                );
            }
            if let Some(e) = &r.error {
                let _ = writeln!(problems, "{}:{}:{}: {}", r.script, e.line, e.column, e.message);
            }
        }
        if !problems.is_empty() {
            out.push('\n');
            out.push_str(&problems);
        }
        let _ = writeln!(out, "\n{} passed, {} failed", self.passed, self.failed);
        out
    }
}
