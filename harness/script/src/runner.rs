//! The experiment runner: collects `*.rhai` scripts, runs each in a fresh sandboxed engine with
//! its own output folder `DIR/<stem>/`, and reports.
//!
//! A script **passes** when it runs to the end, records at least one assertion and every
//! assertion holds; it **fails** when an assertion fails (or it asserts nothing); it is an
//! **error** when it does not compile or stops with a runtime error (reported as
//! `file:line:column: message`). [`run_all`] writes `DIR/summary.json`; [`Summary::table`] is
//! the text the CLI prints.

use crate::api::{self, EngineLimits};
use crate::context::{fmt_num, Assertion, Metric, RunLimits, Scope};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use thiserror::Error;

/// Sandbox limits of one script.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub engine: EngineLimits,
    /// Base steps of one `run`.
    pub max_steps: u64,
    /// Recorded values (rows × columns) of one `run`.
    pub max_values: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { engine: EngineLimits::default(), max_steps: 20_000_000, max_values: 20_000_000 }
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
    pub limits: Limits,
    /// Show progress bars (on a terminal).
    pub progress: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Pass,
    Fail,
    Error,
}

/// A compile or runtime error with its place in the script.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScriptError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}

/// The outcome of one script.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScriptReport {
    pub script: String,
    pub stem: String,
    pub status: Status,
    pub wall_s: f64,
    pub error: Option<ScriptError>,
    pub metrics: Vec<Metric>,
    pub assertions: Vec<Assertion>,
    pub outputs: Vec<String>,
}

impl ScriptReport {
    pub fn passed_assertions(&self) -> usize {
        self.assertions.iter().filter(|a| a.passed).count()
    }
    pub fn failed_assertions(&self) -> usize {
        self.assertions.len() - self.passed_assertions()
    }
}

/// All scripts of one runner call.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub scripts: Vec<ScriptReport>,
    pub passed: usize,
    pub failed: usize,
}

#[derive(Debug, Error)]
pub enum RunnerError {
    #[error("{path}: no such script file or folder")]
    NotFound { path: String },
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("no *.rhai scripts found in {paths}{filter}")]
    NoScripts { paths: String, filter: String },
    #[error("writing {path}: {source}")]
    Json { path: String, source: serde_json::Error },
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
    ScriptError { line: pos.line().unwrap_or(0), column: pos.position().unwrap_or(0), message }
}

/// Remove the outputs of an earlier run (`*.csv`, `*.svg`, `log.txt` directly in `dir`).
fn clear_outputs(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for p in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        let stale = p.is_file()
            && (p.extension().is_some_and(|e| e == "csv" || e == "svg")
                || p.file_name().is_some_and(|n| n == "log.txt"));
        if stale {
            let _ = std::fs::remove_file(&p);
        }
    }
}

/// Run one script with output folder `out_dir` (created; the outputs of an earlier run there —
/// `*.csv`, `*.svg`, `log.txt` — are removed first, so the folder shows this run only).
pub fn run_script(path: &Path, out_dir: &Path, limits: &Limits, progress: bool) -> ScriptReport {
    let start = Instant::now();
    clear_outputs(out_dir);
    let script_dir = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let scope = Scope::new(
        &script_dir,
        out_dir,
        RunLimits { max_steps: limits.max_steps, max_values: limits.max_values },
        progress,
    );
    let error = match std::fs::read_to_string(path) {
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
                    let _ = std::fs::create_dir_all(out_dir);
                    engine.run_ast(&ast).err().map(|e| runtime_error(&e, limits))
                }
            }
        }
    };
    let ctx = scope.finish();
    let (assertions, metrics, outputs, log) =
        ctx.map_or_else(Default::default, |c| (c.assertions, c.metrics, c.outputs, c.log));
    if !log.is_empty() {
        let _ = std::fs::create_dir_all(out_dir);
        let _ = std::fs::write(out_dir.join("log.txt"), log);
    }
    let mut error = error;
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
    }
}

/// Run every script of `opts`, write `out/summary.json`, return the summary.
pub fn run_all(opts: &RunnerOptions) -> Result<Summary, RunnerError> {
    let scripts = collect_scripts(&opts.paths, opts.filter.as_deref())?;
    std::fs::create_dir_all(&opts.out).map_err(io(&opts.out))?;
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
        reports.push(run_script(s, &opts.out.join(&stem), &opts.limits, opts.progress));
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let passed = reports.iter().filter(|r| r.status == Status::Pass).count();
    let summary = Summary { failed: reports.len() - passed, passed, scripts: reports };
    let path = opts.out.join("summary.json");
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|source| RunnerError::Json { path: path.display().to_string(), source })?;
    std::fs::write(&path, json).map_err(io(&path))?;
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
