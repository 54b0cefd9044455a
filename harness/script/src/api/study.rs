//! `sweep(sys, t_end, grid [, opts])`, `monte_carlo(sys, t_end, n, dists [, opts])` and the
//! result `Table` ([`torsion_master::study`]): parallel studies over any `System`.
//!
//! A study runs every row on a fresh system built from the `System`'s description with the
//! row's parameter values, over the worker threads of [`set_exec`] (the CLI's `--threads`)
//! and only the rows of its shard (`--shard K/N`), measures the metrics of `opts.metrics`
//! while the run streams, and writes the table as `<name>.csv` into the script's output
//! folder (registered as an output, like `run`'s CSV). A progress bar is shown on a terminal
//! once a study has run for a second.

use super::system::{file_stem, System};
use super::{check_options, err, finite, int, nums, opt_num, to_array, type_of, Res};
use crate::context;
use rhai::{CustomType, Dynamic, Engine, FnPtr, Map, NativeCallContext, TypeBuilder};
use std::rc::Rc;
use std::sync::RwLock;
use std::time::{Duration, Instant};
use torsion_master::metrics::StepOptions;
use torsion_master::study::{
    Deadline, Dist, Exec, Metric, MetricOptions, MetricSpec, Plan, Study, StudyError, Table as StudyTable,
};

static EXEC: RwLock<Exec> = RwLock::new(Exec { threads: None, shard: None });

/// Threads and shard of every study from now on (the CLI sets them once before the scripts run).
pub fn set_exec(e: Exec) {
    *EXEC.write().unwrap_or_else(|p| p.into_inner()) = e;
}

/// The current [`Exec`].
pub fn exec() -> Exec {
    *EXEC.read().unwrap_or_else(|p| p.into_inner())
}

/// The script's `Table`: the rows of a study (or of this shard of it).
#[derive(Debug, Clone)]
pub struct Table {
    /// The rows, shared between the script's copies of the table.
    pub t: Rc<StudyTable>,
    /// Path of the CSV the study wrote, `<out>/<name>.csv`.
    pub csv: String,
}

const SWEEP_OPTS: &[&str] = &["name", "metrics", "zip", "window", "limit", "tol", "bound", "step", "compiled"];
const MC_OPTS: &[&str] = &["name", "metrics", "seed", "window", "limit", "tol", "bound", "step", "compiled"];

/// `opts.compiled` (or `torsion run --compiled`): the rows by the system's generated code
/// (`torsion_codegen::compiled::StudyEngine`, built once per structure), the same table.
fn compiled_engine(st: Study, opts: &Map, what: &str) -> Res<Study> {
    let on = match opts.get("compiled") {
        None => super::system::compiled(),
        Some(c) => c
            .as_bool()
            .or_else(|_| err(format!("{what}: option 'compiled' must be true or false, got {}", type_of(c))))?,
    };
    if !on {
        return Ok(st);
    }
    let engine = torsion_codegen::compiled::Cache::default_dir()
        .and_then(|cache| torsion_codegen::compiled::StudyEngine::new(st.desc(), &cache))
        .or_else(|e| err(format!("{what}: compiled: {e}")))?;
    Ok(st.with_engine(std::sync::Arc::new(engine)))
}

fn metrics_of(opts: &Map, what: &str) -> Res<Vec<MetricSpec>> {
    let Some(m) = opts.get("metrics") else {
        return err(format!(
            "{what}: option 'metrics' is required: recorded aliases to metric names, e.g. #{{ w_l: [\"overshoot\", \"settling_time\"] }}"
        ));
    };
    let Some(m) = m.read_lock::<Map>() else {
        return err(format!(
            "{what}: option 'metrics' must be a map of aliases to arrays of names, got {}",
            type_of(m)
        ));
    };
    let mut out = Vec::new();
    for (alias, names) in m.iter() {
        let list: Vec<Dynamic> = match names.read_lock::<rhai::Array>() {
            Some(a) => a.clone(),
            None => vec![names.clone()],
        };
        for n in list {
            let Ok(name) = n.clone().into_string() else {
                return err(format!("{what}: metrics.{alias}: metric names are strings, got {}", type_of(&n)));
            };
            let metric = Metric::parse(alias, &name).or_else(|e| err(format!("{what}: {e}")))?;
            out.push(MetricSpec { alias: alias.to_string(), metric });
        }
    }
    Ok(out)
}

fn metric_options(opts: &Map, what: &str) -> Res<MetricOptions> {
    let mut o = MetricOptions::default();
    if let Some(w) = opts.get("window") {
        let v = nums(w, &format!("{what}: option 'window'"))?;
        if v.len() != 2 {
            return err(format!("{what}: option 'window' must be [t0, t1], got {} numbers", v.len()));
        }
        o.window = Some((v[0], v[1]));
    }
    o.limit = opt_num(opts, "limit", what)?;
    o.tol = opt_num(opts, "tol", what)?.unwrap_or(o.limit.map_or(0.0, |l| 1e-9 * l.abs()));
    if let Some(b) = opts.get("bound") {
        let b = finite(b, &format!("{what}: option 'bound'"))?;
        if b <= 0.0 {
            return err(format!("{what}: option 'bound' = {b} must be > 0"));
        }
        o.bound = b;
    }
    if let Some(s) = opts.get("step") {
        let Some(s) = s.read_lock::<Map>() else {
            return err(format!("{what}: option 'step' must be a map of step_info options, got {}", type_of(s)));
        };
        let w = format!("{what}: option 'step'");
        check_options(&s, &w, &["t_step", "y0", "final", "settling", "rise"])?;
        let mut so = StepOptions {
            t_step: opt_num(&s, "t_step", &w)?,
            y0: opt_num(&s, "y0", &w)?,
            y_final: opt_num(&s, "final", &w)?,
            ..StepOptions::default()
        };
        if let Some(x) = opt_num(&s, "settling", &w)? {
            so.settling = x;
        }
        if let Some(r) = s.get("rise") {
            let r = nums(r, &format!("{w}.rise"))?;
            if r.len() != 2 {
                return err(format!("{w}.rise must be [lo, hi]"));
            }
            so.rise = (r[0], r[1]);
        }
        if !(so.settling > 0.0 && so.settling < 1.0) {
            return err(format!("{w}.settling = {} must be in (0, 1)", so.settling));
        }
        if !(0.0 <= so.rise.0 && so.rise.0 < so.rise.1 && so.rise.1 <= 1.0) {
            return err(format!("{w}.rise = [{}, {}] needs 0 <= lo < hi <= 1", so.rise.0, so.rise.1));
        }
        o.step = so;
    }
    Ok(o)
}

fn output_name(opts: &Map, default: &str, what: &str) -> Res<String> {
    if let Some(n) = opts.get("name") {
        let Ok(n) = n.clone().into_string() else {
            return err(format!("{what}: option 'name' must be a string, got {}", type_of(n)));
        };
        return file_stem(&n, what);
    }
    let dir = context::with(|c| c.out_dir.clone());
    let taken = |n: &str| context::with(|c| c.outputs.contains(&dir.join(format!("{n}.csv")).display().to_string()));
    let mut name = default.to_string();
    let mut k = 2;
    while taken(&name) {
        name = format!("{default}_{k}");
        k += 1;
    }
    Ok(name)
}

/// Check the run length against the script's limit, run the study (progress bar after 1 s on
/// a terminal), write the CSV, register it.
fn run_study(st: Study, name: String, what: &str) -> Res<Table> {
    let limits = context::with(|c| c.limits);
    if st.steps_per_run() > limits.max_steps {
        return err(format!(
            "{what}: one run takes {} base steps, more than the limit {} of one run",
            st.steps_per_run(),
            limits.max_steps
        ));
    }
    let ex = exec();
    let show = context::with(|c| c.show_progress);
    let n = ex.shard.map_or(st.len(), |s| (st.len() + s.count - 1 - s.index) / s.count);
    let bar = indicatif::ProgressBar::with_draw_target(Some(n as u64), indicatif::ProgressDrawTarget::hidden());
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("  {msg} [{bar:30}] {pos}/{len} runs {elapsed} ({eta} left)")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(name.clone());
    let start = Instant::now();
    let shown = std::sync::atomic::AtomicBool::new(false);
    let progress = || {
        bar.inc(1);
        if show && start.elapsed() > Duration::from_secs(1) && !shown.swap(true, std::sync::atomic::Ordering::Relaxed) {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
    };
    // the script's time limit holds around the rows too (the engine's hook does not see them)
    let deadline = context::with(|c| c.deadline.map(|at| Deadline { at, limit: c.limits.timeout }));
    let t = st.run_until(&ex, &progress, deadline).or_else(|e| match e {
        StudyError::TimeLimit { .. } => {
            err(format!("{what}: {e}; `torsion run --timeout SECONDS` changes the script's time limit (stopped)"))
        }
        e => err(format!("{what}: {e}")),
    });
    bar.finish_and_clear();
    let t = t?;
    let dir = context::with(|c| c.out_dir.clone());
    torsion_core::output::own_dir(&dir).or_else(|e| err(e.to_string()))?;
    let path = dir.join(format!("{name}.csv"));
    let side = t.sidecar_path(&path);
    context::claim_output(&path, what)?;
    if let Some(s) = &side {
        context::claim_output(s, what)?;
    }
    // the table is charged to the output budget before it is written: over the budget, nothing is
    let text = t.to_csv().or_else(|e| err(format!("{what}: {e}")))?;
    context::charge_output(text.len() as u64, &format!("{what} table {}", path.display()))?;
    t.write_csv_text(&path, &text).or_else(|e| err(format!("{what}: {e}")))?;
    let csv = path.display().to_string();
    if let Some(s) = &side {
        context::charge_output(std::fs::metadata(s).map_or(0, |m| m.len()), what)?;
    }
    for p in std::iter::once(&path).chain(&side) {
        context::with(|c| c.outputs.push(p.display().to_string()));
    }
    Ok(Table { t: Rc::new(t), csv })
}

fn t_end_of(t: &Dynamic, what: &str) -> Res<f64> {
    let t = finite(t, &format!("{what}: t_end"))?;
    if t <= 0.0 {
        return err(format!("{what}: t_end = {t} must be > 0 (s)"));
    }
    Ok(t)
}

/// `sweep(sys, t_end, grid, opts)`.
pub fn sweep(sys: &System, t_end: &Dynamic, grid: &Map, opts: &Map) -> Res<Table> {
    const W: &str = "sweep";
    check_options(opts, W, SWEEP_OPTS)?;
    let t_end = t_end_of(t_end, W)?;
    if grid.is_empty() {
        return err(
            "sweep: the grid is empty: map parameter paths to arrays of values, e.g. #{ \"ctrl.Kp\": [0.01, 0.02] }",
        );
    }
    let mut paths = Vec::new();
    let mut values = Vec::new();
    for (p, v) in grid.iter() {
        paths.push(p.to_string());
        let vs = match v.read_lock::<rhai::Array>() {
            Some(_) => nums(v, &format!("sweep: grid '{p}'"))?,
            None => return err(format!("sweep: grid '{p}' must be an array of numbers, got {}", type_of(v))),
        };
        values.push(vs);
    }
    let zip = match opts.get("zip") {
        None => false,
        Some(z) => {
            z.as_bool().or_else(|_| err(format!("sweep: option 'zip' must be true or false, got {}", type_of(z))))?
        }
    };
    sys.fmus.keep(&sys.desc); // the rows make instances of the FMUs the system keeps loaded
    let st = Study::new(
        sys.desc.clone(),
        t_end,
        Plan::Grid { paths, values, zip },
        metrics_of(opts, W)?,
        metric_options(opts, W)?,
    )
    .or_else(|e| err(format!("{W}: {e}")))?;
    let st = compiled_engine(st, opts, W)?;
    let name = output_name(opts, "sweep", W)?;
    run_study(st, name, W)
}

/// `monte_carlo(sys, t_end, n, dists, opts)`.
pub fn monte_carlo(sys: &System, t_end: &Dynamic, n: &Dynamic, dists: &Map, opts: &Map) -> Res<Table> {
    const W: &str = "monte_carlo";
    check_options(opts, W, MC_OPTS)?;
    let t_end = t_end_of(t_end, W)?;
    let n = int(n, "monte_carlo: n")?;
    if !(1..=torsion_master::study::MAX_RUNS as i64).contains(&n) {
        return err(format!("monte_carlo: n = {n} runs: must be in [1, {}]", torsion_master::study::MAX_RUNS));
    }
    if dists.is_empty() {
        return err("monte_carlo: no distribution: map parameter paths to e.g. #{ uniform: [lo, hi] }");
    }
    let mut paths = Vec::new();
    let mut ds = Vec::new();
    for (p, d) in dists.iter() {
        let Some(m) = d.read_lock::<Map>() else {
            return err(format!(
                "monte_carlo: distribution of '{p}' must be a map like #{{ uniform: [lo, hi] }}, got {}",
                type_of(d)
            ));
        };
        if m.len() != 1 {
            return err(format!(
                "monte_carlo: distribution of '{p}' must have exactly one of uniform, normal, lognormal; got {} keys",
                m.len()
            ));
        }
        let (kind, args) = m.iter().next().expect("one key");
        let a = nums(args, &format!("monte_carlo: '{p}' {kind}"))?;
        if a.len() != 2 {
            return err(format!("monte_carlo: '{p}' {kind} takes two numbers, got {}", a.len()));
        }
        ds.push(Dist::new(kind, a[0], a[1], p).or_else(|e| err(format!("{W}: {e}")))?);
        paths.push(p.to_string());
    }
    let seed = match opts.get("seed") {
        None => torsion_master::study::DEFAULT_SEED,
        Some(s) => {
            let s = int(s, "monte_carlo: option 'seed'")?;
            if s < 0 {
                return err(format!("monte_carlo: option 'seed' = {s} must be >= 0"));
            }
            s as u64
        }
    };
    let plan = Plan::MonteCarlo { paths, dists: ds, n: n as usize, seed };
    sys.fmus.keep(&sys.desc); // the rows make instances of the FMUs the system keeps loaded
    let st = Study::new(sys.desc.clone(), t_end, plan, metrics_of(opts, W)?, metric_options(opts, W)?)
        .or_else(|e| err(format!("{W}: {e}")))?;
    let st = compiled_engine(st, opts, W)?;
    let name = output_name(opts, "monte_carlo", W)?;
    run_study(st, name, W)
}

impl Table {
    fn column(&self, name: &str) -> Res<Vec<f64>> {
        self.t.column(name).map_or_else(
            || err(format!("table has no column '{name}'; columns: run, {}, error", self.t.columns.join(", "))),
            Ok,
        )
    }
    fn row_map(&self, r: &torsion_master::study::Row) -> Map {
        let mut m = Map::new();
        m.insert("run".into(), Dynamic::from_int(r.run as i64));
        for (c, name) in self.t.columns.iter().enumerate() {
            m.insert(name.as_str().into(), Dynamic::from_float(self.t.value(r, c)));
        }
        m.insert("error".into(), r.error.clone().map_or(Dynamic::UNIT, Dynamic::from));
        m.insert("ended".into(), r.ended.clone().map_or(Dynamic::UNIT, Dynamic::from));
        m
    }
    fn quantile(&self, name: &str, p: f64) -> Res<f64> {
        self.column(name)?;
        if !(0.0..=1.0).contains(&p) {
            return err(format!("quantile('{name}', {p}): p must be in [0, 1]"));
        }
        self.t
            .quantile(name, p)
            .map_or_else(|| err(format!("quantile('{name}', {p}): no row has a value (all runs failed?)")), Ok)
    }
    fn filter(&self, ctx: &NativeCallContext, f: &FnPtr) -> Res<Table> {
        let mut keep = Vec::with_capacity(self.t.rows.len());
        for r in &self.t.rows {
            let v: Dynamic = f.call_within_context(ctx, (self.row_map(r),))?;
            keep.push(
                v.as_bool()
                    .or_else(|_| err(format!("filter: the function must return true or false, got {}", type_of(&v))))?,
            );
        }
        let mut it = keep.into_iter();
        Ok(Table { t: Rc::new(self.t.filtered(|_| it.next().unwrap_or(false))), csv: self.csv.clone() })
    }
}

impl CustomType for Table {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("Table")
            .with_fn("len", |t: &mut Table| t.t.rows.len() as i64)
            .with_get("columns", |t: &mut Table| -> rhai::Array {
                std::iter::once("run".to_string())
                    .chain(t.t.columns.iter().cloned())
                    .chain(["error".to_string(), "ended".to_string()])
                    .map(Dynamic::from)
                    .collect()
            })
            .with_get("csv", |t: &mut Table| t.csv.clone())
            .with_get("failed", |t: &mut Table| t.t.failed() as i64)
            .with_get("errors", |t: &mut Table| -> rhai::Array {
                t.t.rows.iter().filter_map(|r| r.error.clone()).map(Dynamic::from).collect()
            })
            .with_fn("column", |t: &mut Table, name: &str| -> Res<rhai::Array> {
                if name == "error" {
                    return Ok(t.t.rows.iter().map(|r| r.error.clone().map_or(Dynamic::UNIT, Dynamic::from)).collect());
                }
                if name == "ended" {
                    return Ok(t.t.rows.iter().map(|r| r.ended.clone().map_or(Dynamic::UNIT, Dynamic::from)).collect());
                }
                Ok(to_array(&t.column(name)?))
            })
            .with_fn("sorted", |t: &mut Table, name: &str| -> Res<rhai::Array> {
                let mut v: Vec<f64> = t.column(name)?.into_iter().filter(|x| x.is_finite()).collect();
                v.sort_by(f64::total_cmp);
                Ok(to_array(&v))
            })
            .with_fn("row", |t: &mut Table, i: Dynamic| -> Res<Map> {
                let i = int(&i, "row(i): i")?;
                match usize::try_from(i).ok().and_then(|i| t.t.rows.get(i)) {
                    Some(r) => Ok(t.row_map(r)),
                    None => err(format!("row({i}): the table has {} rows", t.t.rows.len())),
                }
            })
            .with_fn("filter", |ctx: NativeCallContext, t: &mut Table, f: FnPtr| t.filter(&ctx, &f))
            .with_fn("quantile", |t: &mut Table, name: &str, p: Dynamic| {
                let p = finite(&p, "quantile(name, p): p")?;
                t.quantile(name, p)
            })
            .with_fn("median", |t: &mut Table, name: &str| t.quantile(name, 0.5))
            .with_fn("min", |t: &mut Table, name: &str| t.quantile(name, 0.0))
            .with_fn("max", |t: &mut Table, name: &str| t.quantile(name, 1.0))
            .with_fn("mean", |t: &mut Table, name: &str| -> Res<f64> {
                let v: Vec<f64> = t.column(name)?.into_iter().filter(|x| !x.is_nan()).collect();
                if v.is_empty() {
                    return err(format!("mean('{name}'): no row has a value"));
                }
                Ok(v.iter().sum::<f64>() / v.len() as f64)
            });
    }
}

/// Register `Table`, `sweep` and `monte_carlo` with `e`.
pub fn register(e: &mut Engine) {
    e.build_type::<Table>();
    e.register_fn("sweep", |s: System, t: Dynamic, g: Map| sweep(&s, &t, &g, &Map::new()));
    e.register_fn("sweep", |s: System, t: Dynamic, g: Map, o: Map| sweep(&s, &t, &g, &o));
    e.register_fn("monte_carlo", |s: System, t: Dynamic, n: Dynamic, d: Map| monte_carlo(&s, &t, &n, &d, &Map::new()));
    e.register_fn("monte_carlo", |s: System, t: Dynamic, n: Dynamic, d: Map, o: Map| monte_carlo(&s, &t, &n, &d, &o));
}
