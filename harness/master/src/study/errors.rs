//! [`StudyError`]: what is wrong with a study, each variant naming the option, path or value,
//! and carrying them as fields ([`GridProblem`], [`DistProblem`], [`MetricProblem`],
//! [`MergeProblem`] say which rule a value breaks).

use std::path::PathBuf;
use thiserror::Error;
use torsion_core::{clip_text, Num};

/// Longest user text (a distribution kind, a sidecar field) repeated in a message, in characters.
pub(super) const MAX_SHOWN: usize = 200;

/// A bad study specification (each names the option, path or value and the rule), or a study
/// stopped by a limit.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StudyError {
    /// A varied path that is not a settable parameter of the description, or given twice.
    #[error("parameter '{path}': {why}")]
    Path {
        /// The path as given, `instance.variable`.
        path: String,
        /// What is wrong.
        why: PathProblem,
    },
    /// The values of one grid path: empty, non-finite, or a `zip` length mismatch.
    #[error("grid '{path}': {why}")]
    Grid {
        /// The path whose values are wrong.
        path: String,
        /// What is wrong.
        why: GridProblem,
    },
    /// A distribution with non-finite or out-of-range parameters, or of unknown kind.
    #[error("distribution of '{path}': {why}")]
    Dist {
        /// The path the distribution is for.
        path: String,
        /// The rule the distribution breaks.
        why: DistProblem,
    },
    /// A metric of an alias that is not recorded, of an unknown name, or without its option.
    #[error("metric '{alias}.{metric}': {why}")]
    Metric {
        /// The recorded alias the metric is asked of.
        alias: String,
        /// The metric name as given.
        metric: String,
        /// What is wrong.
        why: MetricProblem,
    },
    /// The study's description does not build.
    #[error("the system: {error}")]
    System {
        /// The master's error, as text.
        error: String,
    },
    /// `t_end` not finite or not > 0.
    #[error("t_end = {t_end} must be finite and > 0 (s)")]
    TEnd {
        /// `t_end` as given, s.
        t_end: f64,
    },
    /// `t_end` not on the description's time grid.
    #[error("t_end: {why}")]
    TEndGrid {
        /// The master's grid error, as text.
        why: String,
    },
    /// A plan without a path.
    #[error("the study varies no parameter: give at least one path")]
    NoPath,
    /// A full-factorial grid of more than `max` rows.
    #[error("the grid has more than {max} rows (the most one study runs)")]
    GridTooLarge {
        /// [`super::MAX_RUNS`].
        max: usize,
    },
    /// A Monte Carlo row count outside `[1, max]`.
    #[error("n = {n} runs: must be in [1, {max}]")]
    Runs {
        /// `n` as given.
        n: usize,
        /// [`super::MAX_RUNS`].
        max: usize,
    },
    /// A Monte Carlo plan whose distributions do not pair with its paths.
    #[error("one distribution per path: {dists} distributions for {paths} paths")]
    DistCount {
        /// Distributions given.
        dists: usize,
        /// Paths given.
        paths: usize,
    },
    /// More base steps in all rows together than one study may run.
    #[error(
        "{rows} runs x {steps} base steps = {} base steps, more than the limit {limit} of one study",
        *.rows as u128 * *.steps as u128
    )]
    TooManySteps {
        /// Rows of the study.
        rows: usize,
        /// Base steps of one row.
        steps: u64,
        /// [`super::MAX_TOTAL_STEPS`].
        limit: u64,
    },
    /// No metric asked for.
    #[error("no metric: give at least one, e.g. #{{ w_l: [\"overshoot\"] }}")]
    NoMetric,
    /// A window that is not `t0 ≤ t1`, both finite.
    #[error("window [{t0}, {t1}]: needs finite t0 <= t1")]
    Window {
        /// Start of the window as given, s.
        t0: f64,
        /// End of the window as given, s.
        t1: f64,
    },
    /// A window that does not overlap the run.
    #[error(
        "window [{}, {}] s lies outside the run [{}, {}] s: every window metric would be NaN; give a window inside the run",
        Num(*.t0), Num(*.t1), Num(*.start), Num(*.end)
    )]
    WindowOutside {
        /// Start of the window, s.
        t0: f64,
        /// End of the window, s.
        t1: f64,
        /// Start time of the run, s.
        start: f64,
        /// End time of the run (`t_end`), s.
        end: f64,
    },
    /// A `frac_at_limit` tolerance outside `[0, limit)`.
    #[error("tol = {tol}: needs 0 <= tol < limit = {limit}")]
    Tol {
        /// The tolerance given.
        tol: f64,
        /// The limit given.
        limit: f64,
    },
    /// A thread count outside `[1, max]`.
    #[error("threads = {threads}: must be in [1, {max}]")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// [`super::MAX_THREADS`].
        max: usize,
    },
    /// The worker threads could not be started.
    #[error("cannot start {threads} worker threads: {why}")]
    ThreadPool {
        /// Threads asked for.
        threads: usize,
        /// The system's reason.
        why: String,
    },
    /// The table could not be serialized as CSV.
    #[error("writing the table: {why}")]
    TableText {
        /// The CSV writer's error.
        why: String,
    },
    /// A table (or its sidecar) could not be written.
    #[error("{}: {why}", .file.display())]
    Write {
        /// The file being written.
        file: PathBuf,
        /// What failed (the output writer's message).
        why: String,
    },
    /// The study ran into its deadline ([`super::Study::run_until`]): `done` of `rows` rows
    /// had finished; the rows after it were not run.
    #[error("the time limit of {limit_s} s was reached after {done} of {rows} runs (the other runs were not started)")]
    TimeLimit {
        /// The time limit, s.
        limit_s: f64,
        /// Rows that had finished.
        done: usize,
        /// Rows of the study (or shard).
        rows: usize,
    },
    /// A shard specification out of range or not of the form `K/N`.
    #[error("shard '{spec}': {why}")]
    Shard {
        /// The shard as given, e.g. `4/4`.
        spec: String,
        /// The rule it breaks.
        why: ShardRule,
    },
    /// Shard tables that cannot be merged (missing, of another study, duplicated, unreadable).
    #[error("merge: {why}")]
    Merge {
        /// What is wrong, with the files involved.
        why: MergeProblem,
    },
}

/// Why a varied path is refused ([`StudyError::Path`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PathProblem {
    /// The path is in the plan twice.
    #[error("given twice")]
    GivenTwice,
    /// The description refuses it: the master's error (unknown instance or variable, not
    /// settable, a value it refuses).
    #[error("{0}")]
    NotSettable(String),
}

/// Why the values of a grid path are refused ([`StudyError::Grid`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GridProblem {
    /// No value.
    #[error("the array of values is empty")]
    Empty,
    /// A NaN or infinite value.
    #[error("value {value} is not finite")]
    NotFinite {
        /// The first such value.
        value: f64,
    },
    /// `zip`: an array of another length than the first path's.
    #[error("zip: {len} values, but '{first}' has {first_len} (paired arrays must have one length)")]
    ZipLength {
        /// Values of this path.
        len: usize,
        /// The first path of the grid.
        first: String,
        /// Values of the first path.
        first_len: usize,
    },
}

/// The rule a distribution breaks ([`StudyError::Dist`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DistProblem {
    /// A parameter that is NaN or infinite.
    #[error("{kind} [{a}, {b}]: both numbers must be finite")]
    NotFinite {
        /// The distribution kind as given (clipped).
        kind: String,
        /// First parameter.
        a: f64,
        /// Second parameter.
        b: f64,
    },
    /// `uniform` with `lo > hi`.
    #[error("uniform [lo, hi] = [{lo}, {hi}]: needs lo <= hi")]
    UniformOrder {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// `uniform` whose width `hi − lo` overflows.
    #[error(
        "uniform [lo, hi] = [{}, {}]: the width hi - lo overflows to inf, so draws would be inf; needs hi - lo <= {}",
        Num(*.lo), Num(*.hi), Num(f64::MAX)
    )]
    UniformWidth {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// A negative spread (`sd` of `normal`, `sigma` of `lognormal`).
    #[error("{kind} [{}, {name}] = [{a}, {b}]: needs {name} >= 0", if *.kind == "normal" { "mean" } else { "mu" })]
    NegativeSpread {
        /// `normal` or `lognormal`.
        kind: &'static str,
        /// `sd` or `sigma`.
        name: &'static str,
        /// The location parameter.
        a: f64,
        /// The spread given.
        b: f64,
    },
    /// `normal` whose draws (up to `sigmas` sd from the mean) overflow.
    #[error(
        "normal [mean, sd] = [{}, {}]: a draw (up to {sigmas} sd from the mean) would overflow to inf",
        Num(*.mean), Num(*.sd)
    )]
    NormalOverflow {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        sd: f64,
        /// Standard deviations a draw can reach.
        sigmas: f64,
    },
    /// `lognormal` whose draws `exp(mu + sigmas·sigma)` overflow.
    #[error(
        "lognormal [mu, sigma] = [{}, {}]: a draw exp(mu + {sigmas} sigma) would overflow to inf; needs mu + {sigmas} sigma <= {}",
        Num(*.mu), Num(*.sigma), Num(f64::MAX.ln())
    )]
    LogNormalOverflow {
        /// Mean of the underlying normal.
        mu: f64,
        /// Standard deviation of the underlying normal.
        sigma: f64,
        /// Standard deviations a draw can reach.
        sigmas: f64,
    },
    /// Not `uniform`, `normal` or `lognormal`.
    #[error("unknown distribution '{kind}'; use uniform, normal or lognormal")]
    UnknownKind {
        /// The kind as given (clipped to [`MAX_SHOWN`] characters).
        kind: String,
    },
}

/// Why a metric is refused ([`StudyError::Metric`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MetricProblem {
    /// The alias is not recorded by the description.
    #[error("'{alias}' is not a recorded alias; recorded: {}", .recorded.join(", "))]
    NotRecorded {
        /// The alias asked for.
        alias: String,
        /// The description's recorded aliases.
        recorded: Vec<String>,
    },
    /// No metric of that name.
    #[error("unknown metric; known: {}", .known.join(", "))]
    Unknown {
        /// The metric names ([`super::METRICS`]).
        known: Vec<&'static str>,
    },
    /// `frac_at_limit` without a finite, positive `limit` option.
    #[error("needs the option 'limit' (finite, > 0)")]
    NeedsLimit,
}

/// Why shard tables cannot be merged ([`StudyError::Merge`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MergeProblem {
    /// No shard folder.
    #[error("no shard folder given")]
    NoFolder,
    /// A shard "folder" that is not one.
    #[error("{} is not a folder", .dir.display())]
    NotAFolder {
        /// The path given.
        dir: PathBuf,
    },
    /// `--out` is, contains or is inside a shard folder.
    #[error(
        "--out {} {relation} the shard folder {}: the merged tables would replace or mix with the shards'; choose an output folder outside every shard folder",
        .out.display(), .dir.display()
    )]
    OutOverlaps {
        /// The output folder.
        out: PathBuf,
        /// The shard folder.
        dir: PathBuf,
        /// `is`, `contains` or `is inside`.
        relation: &'static str,
    },
    /// No `*.shard.json` in any folder.
    #[error(
        "no *.shard.json found in {} (run the script with --shard K/N first)",
        .dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")
    )]
    NoSidecar {
        /// The folders searched.
        dirs: Vec<PathBuf>,
    },
    /// A folder or sidecar that cannot be read.
    #[error("{}: {why}", .file.display())]
    Read {
        /// The file or folder.
        file: PathBuf,
        /// The I/O error.
        why: String,
    },
    /// A sidecar that is not a shard sidecar's JSON.
    #[error("{}: not a shard sidecar: {why}", .file.display())]
    NotSidecar {
        /// The sidecar.
        file: PathBuf,
        /// The JSON error.
        why: String,
    },
    /// A sidecar of another format.
    #[error("{}: format is \"{found}\", expected \"{expected}\"", .file.display())]
    Format {
        /// The sidecar.
        file: PathBuf,
        /// Its `format` (clipped).
        found: String,
        /// `torsion-study-shard`.
        expected: &'static str,
    },
    /// Two sidecars of different studies.
    #[error(
        "{} and {} are shards of different studies (fingerprints {} and {}): the script, its system or the study options differ; merge only the shards of one run",
        .first.display(), .other.display(), .first_study, .other_study
    )]
    DifferentStudies {
        /// The first sidecar.
        first: PathBuf,
        /// The sidecar that differs.
        other: PathBuf,
        /// The first's fingerprint (clipped).
        first_study: String,
        /// The other's fingerprint (clipped).
        other_study: String,
    },
    /// Two sidecars of one study that differ in `field`.
    #[error("{} and {} differ in \"{field}\": {first_value} and {other_value}", .first.display(), .other.display())]
    FieldDiffers {
        /// The first sidecar.
        first: PathBuf,
        /// The sidecar that differs.
        other: PathBuf,
        /// `shards`, `rows` or `csv`.
        field: &'static str,
        /// The first's value (clipped).
        first_value: String,
        /// The other's value (clipped).
        other_value: String,
    },
    /// A shard index `≥` its count.
    #[error("{}: shard {shard} of {count} is out of range", .file.display())]
    ShardOutOfRange {
        /// The sidecar.
        file: PathBuf,
        /// Its shard index.
        shard: usize,
        /// The shard count.
        count: usize,
    },
    /// One shard index in two sidecars.
    #[error("{}: shard {shard} of {count} is given twice", .file.display())]
    ShardTwice {
        /// The second sidecar of that index.
        file: PathBuf,
        /// The shard index.
        shard: usize,
        /// The shard count.
        count: usize,
    },
    /// Shards without a sidecar in any folder.
    #[error(
        "{}: shard(s) {} of {count} missing",
        .table.display(), .missing.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", ")
    )]
    Missing {
        /// The sidecar's path relative to the shard folders.
        table: PathBuf,
        /// The missing shard indices.
        missing: Vec<usize>,
        /// The shard count.
        count: usize,
    },
    /// A sidecar whose `csv` is not a `.csv` file next to it.
    #[error("{}: \"csv\" must name a .csv file next to it", .file.display())]
    CsvName {
        /// The sidecar.
        file: PathBuf,
    },
    /// A shard CSV that cannot be read or parsed.
    #[error("{}: {why}", .file.display())]
    Csv {
        /// The CSV.
        file: PathBuf,
        /// The reader's error.
        why: String,
    },
    /// A shard CSV whose header differs from the first shard's.
    #[error("{}: its header differs from the other shards'", .file.display())]
    HeaderDiffers {
        /// The CSV.
        file: PathBuf,
    },
    /// A CSV row whose first cell is not a run index.
    #[error("{}: a row without a run index", .file.display())]
    NoRunIndex {
        /// The CSV.
        file: PathBuf,
    },
    /// A run in the table of a shard it does not belong to.
    #[error("{}: run {run} does not belong to shard {shard} of {count}", .file.display())]
    WrongShard {
        /// The CSV.
        file: PathBuf,
        /// The run index.
        run: usize,
        /// The shard of the CSV.
        shard: usize,
        /// The shard count.
        count: usize,
    },
    /// A run in two shards' tables.
    #[error(
        "{}: run {run} is in the shards more than once (each run must be in exactly one shard's table)",
        .table.display()
    )]
    RunTwice {
        /// The table (relative path of its sidecar).
        table: PathBuf,
        /// The run index.
        run: usize,
    },
    /// Not every run `0..rows` once.
    #[error("{}: the shards hold {found} rows, the study has {rows} (runs 0..{rows} each once)", .table.display())]
    RowCount {
        /// The table (relative path of its sidecar).
        table: PathBuf,
        /// Rows found in the shards.
        found: usize,
        /// Rows of the study.
        rows: usize,
    },
    /// The merged table could not be written.
    #[error("{}: {why}", .file.display())]
    Write {
        /// The merged CSV.
        file: PathBuf,
        /// What failed.
        why: String,
    },
}

/// `s` clipped to [`MAX_SHOWN`] characters.
pub(super) fn shown(s: &str) -> String {
    clip_text(s, MAX_SHOWN)
}

/// The rule a shard specification breaks ([`StudyError::Shard`]).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ShardRule {
    /// Not `K/N`.
    #[error("expected K/N, e.g. 0/4 (K is 0-based)")]
    NotKOverN,
    /// `K` is not a non-negative integer.
    #[error("K must be a non-negative integer (0-based)")]
    BadIndex,
    /// `N` is not a positive integer.
    #[error("N must be a positive integer")]
    BadCount,
    /// `N` outside `[1, max]`.
    #[error("the shard count must be in [1, {max}], got {count}")]
    CountOutOfRange {
        /// `N` as given.
        count: usize,
        /// The largest shard count.
        max: usize,
    },
    /// `K ≥ N`.
    #[error("the shard index must be in [0, {}] (0-based, below the count {count}), got {index}", count - 1)]
    IndexOutOfRange {
        /// `K` as given.
        index: usize,
        /// `N`.
        count: usize,
    },
}
