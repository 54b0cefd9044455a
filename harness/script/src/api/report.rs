//! Metrics, assertions, key metrics, files, figures and progress for scripts.

use super::system::{file_stem, Run, Series};
use super::{check_options, err, finite, int, nums, opt_num, to_array, type_of, Res};
use crate::context::{self, Assertion, Metric};
use crate::metrics::{self, Oscillation, StepInfo, StepOptions};
use crate::plot::{FigureData, Line};
use rhai::plugin::*;
use rhai::{CustomType, Engine, Map, TypeBuilder};

/// `StepInfo` for scripts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScriptStepInfo(pub StepInfo);

impl CustomType for ScriptStepInfo {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("StepInfo")
            .with_get("rise_time", |s: &mut Self| s.0.rise_time)
            .with_get("settling_time", |s: &mut Self| s.0.settling_time)
            .with_get("settled", |s: &mut Self| s.0.settled)
            .with_get("settling_min", |s: &mut Self| s.0.settling_min)
            .with_get("settling_max", |s: &mut Self| s.0.settling_max)
            .with_get("overshoot", |s: &mut Self| s.0.overshoot)
            .with_get("undershoot", |s: &mut Self| s.0.undershoot)
            .with_get("peak", |s: &mut Self| s.0.peak)
            .with_get("peak_time", |s: &mut Self| s.0.peak_time)
            .with_get("steady_state", |s: &mut Self| s.0.steady_state)
            .with_get("ss_error", |s: &mut Self| s.0.ss_error)
            .with_fn("to_string", |s: &mut Self| format!("{:?}", s.0));
    }
}

/// `Oscillation` for scripts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScriptOscillation(pub Oscillation);

impl CustomType for ScriptOscillation {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("Oscillation")
            .with_get("crossings", |s: &mut Self| s.0.crossings)
            .with_get("p2p", |s: &mut Self| s.0.p2p)
            .with_get("amplitude", |s: &mut Self| s.0.amplitude)
            .with_get("tv_ratio", |s: &mut Self| s.0.tv_ratio)
            .with_fn("to_string", |s: &mut Self| format!("{:?}", s.0));
    }
}

/// `Figure` for scripts.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure(pub FigureData);

impl CustomType for Figure {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("Figure")
            .with_fn("line", |f: &mut Figure, r: Run, alias: &str, label: &str| -> Res<()> {
                let s = r.series(alias)?;
                f.0.lines.push(Line { label: label.into(), x: s.t.to_vec(), y: s.y.to_vec() });
                Ok(())
            })
            .with_fn("series", |f: &mut Figure, s: Series, label: &str| {
                f.0.lines.push(Line { label: label.into(), x: s.t.to_vec(), y: s.y.to_vec() });
            })
            .with_fn("xy", |f: &mut Figure, x: Dynamic, y: Dynamic, label: &str| -> Res<()> {
                let (x, y) = (nums(&x, "xy: xs")?, nums(&y, "xy: ys")?);
                if x.len() != y.len() {
                    return err(format!("xy: {} x values but {} y values", x.len(), y.len()));
                }
                f.0.lines.push(Line { label: label.into(), x, y });
                Ok(())
            })
            .with_fn("labels", |f: &mut Figure, x: &str, y: &str| {
                f.0.x_label = x.into();
                f.0.y_label = y.into();
            })
            .with_fn("save", |f: &mut Figure| save_figure(&f.0));
    }
}

fn save_figure(f: &FigureData) -> Res<String> {
    save_svg(&f.name, &crate::plot::render_svg(f).or_else(err)?)
}

/// Write `svg` as `DIR/<stem>/<name>.svg` (a checked file stem), counted against the output limits.
pub(crate) fn save_svg(name: &str, svg: &str) -> Res<String> {
    let dir = context::with(|c| c.out_dir.clone());
    torsion_core::output::own_dir(&dir).or_else(|e| err(e.to_string()))?;
    let path = dir.join(format!("{name}.svg"));
    let what = format!("figure '{name}'");
    context::claim_output(&path, &what)?;
    context::charge_output(svg.len() as u64, &what)?;
    torsion_core::output::write_bytes(&path, torsion_core::output::Replace::Listed, svg.as_bytes())
        .or_else(|e| err(format!("{what}: {e}")))?;
    let p = path.display().to_string();
    context::with(|c| c.outputs.push(p.clone()));
    Ok(p)
}

fn series_of(d: &Dynamic, what: &str) -> Res<Series> {
    match d.read_lock::<Series>() {
        Some(s) => Ok(s.clone()),
        None => err(format!("{what} must be a Series (e.g. r[\"w_l\"]), got {}", type_of(d))),
    }
}

fn wrap<T>(r: Result<T, metrics::MetricError>) -> Res<T> {
    r.or_else(err)
}

/// A value for an assertion: a number, or `()` (e.g. a disqualified `J1`) as NaN, which fails.
fn measured(d: &Dynamic, what: &str) -> Res<f64> {
    if d.is_unit() {
        return Ok(f64::NAN);
    }
    if let Ok(b) = d.as_bool() {
        return Ok(f64::from(u8::from(b)));
    }
    super::num(d, what)
}

/// Longest assertion text or metric name kept (characters; longer ones are cut with `...`).
const MAX_TEXT: usize = 1000;

fn record(ctx: &NativeCallContext, text: &str, value: f64, op: &str, threshold: Vec<f64>, pass: bool) -> Res<bool> {
    let pos = ctx.call_position();
    let passed = pass && value.is_finite();
    let max = context::with(|c| c.limits.max_records);
    if context::with(|c| c.assertions.len()) >= max {
        return err(format!("assertion limit: the script already recorded {max} assertions, the limit"));
    }
    context::with(|c| {
        c.assertions.push(Assertion {
            text: context::clip(text, MAX_TEXT),
            passed,
            value,
            op: op.into(),
            threshold,
            line: pos.line().unwrap_or(0),
            column: pos.position().unwrap_or(0),
        })
    });
    Ok(passed)
}

fn compare(ctx: &NativeCallContext, text: &str, v: &Dynamic, lim: &Dynamic, op: &str) -> Res<bool> {
    let x = measured(v, &format!("{op} assertion '{text}': value"))?;
    let l = finite(lim, &format!("assertion '{text}': threshold"))?;
    let pass = match op {
        "<" => x < l,
        "<=" => x <= l,
        ">" => x > l,
        _ => x >= l,
    };
    record(ctx, text, x, op, vec![l], pass)
}

/// The metric, assertion, file, figure and progress functions as rhai functions
/// (registered by [`register`]).
#[export_module]
pub mod report_api {
    use super::*;

    /// Step-response characteristics with default thresholds.
    #[rhai_fn(name = "step_info", return_raw)]
    pub fn step_info_default(s: Dynamic) -> Res<ScriptStepInfo> {
        step_info(s, Map::new())
    }
    /// Step-response characteristics; options `t_step`, `y0`, `final`, `settling`, `rise`.
    #[rhai_fn(return_raw)]
    pub fn step_info(s: Dynamic, opts: Map) -> Res<ScriptStepInfo> {
        let s = series_of(&s, "step_info: first argument")?;
        check_options(&opts, "step_info", &["t_step", "y0", "final", "settling", "rise"])?;
        let mut o = StepOptions {
            t_step: opt_num(&opts, "t_step", "step_info")?,
            y0: opt_num(&opts, "y0", "step_info")?,
            y_final: opt_num(&opts, "final", "step_info")?,
            ..StepOptions::default()
        };
        if let Some(x) = opt_num(&opts, "settling", "step_info")? {
            o.settling = x;
        }
        if let Some(r) = opts.get("rise") {
            let r = nums(r, "step_info: option 'rise'")?;
            if r.len() != 2 {
                return err("step_info: option 'rise' must be [lo, hi]");
            }
            o.rise = (r[0], r[1]);
        }
        Ok(ScriptStepInfo(wrap(metrics::step_info(&s.t, &s.y, &o))?))
    }
    /// Root mean square `√(Σ y²/N)` of the series' samples.
    #[rhai_fn(return_raw)]
    pub fn rms(s: Dynamic) -> Res<f64> {
        wrap(metrics::rms(&series_of(&s, "rms")?.y))
    }
    /// Population standard deviation `√(Σ (y − ȳ)²/N)` of the samples.
    #[rhai_fn(return_raw)]
    pub fn std(s: Dynamic) -> Res<f64> {
        wrap(metrics::std(&series_of(&s, "std")?.y))
    }
    /// Sample mean.
    #[rhai_fn(return_raw)]
    pub fn mean(s: Dynamic) -> Res<f64> {
        wrap(metrics::mean(&series_of(&s, "mean")?.y))
    }
    /// `max − min` of the samples.
    #[rhai_fn(return_raw)]
    pub fn peak_to_peak(s: Dynamic) -> Res<f64> {
        wrap(metrics::peak_to_peak(&series_of(&s, "peak_to_peak")?.y))
    }
    /// Fraction of samples with `|y| ≥ limit − 1e-9·limit`.
    #[rhai_fn(name = "frac_at_limit", return_raw)]
    pub fn frac_at_limit_default(s: Dynamic, limit: Dynamic) -> Res<f64> {
        let l = finite(&limit, "frac_at_limit: limit")?;
        wrap(metrics::frac_at_limit(&series_of(&s, "frac_at_limit")?.y, l, 1e-9 * l.abs()))
    }
    /// Fraction of samples with `|y| ≥ limit − tol` (`limit > 0`, `0 ≤ tol < limit`).
    #[rhai_fn(return_raw)]
    pub fn frac_at_limit(s: Dynamic, limit: Dynamic, tol: Dynamic) -> Res<f64> {
        let (l, t) = (finite(&limit, "frac_at_limit: limit")?, finite(&tol, "frac_at_limit: tol")?);
        wrap(metrics::frac_at_limit(&series_of(&s, "frac_at_limit")?.y, l, t))
    }
    /// Oscillation measures with level = the mean and band = 2 % of the peak-to-peak.
    #[rhai_fn(name = "oscillation", return_raw)]
    pub fn oscillation_default(s: Dynamic) -> Res<ScriptOscillation> {
        oscillation(s, Map::new())
    }
    /// Oscillation measures; options `level`, `band`.
    #[rhai_fn(return_raw)]
    pub fn oscillation(s: Dynamic, opts: Map) -> Res<ScriptOscillation> {
        check_options(&opts, "oscillation", &["level", "band"])?;
        let s = series_of(&s, "oscillation")?;
        let o =
            metrics::oscillation(&s.y, opt_num(&opts, "level", "oscillation")?, opt_num(&opts, "band", "oscillation")?);
        Ok(ScriptOscillation(wrap(o)?))
    }

    /// Record the assertion `value < limit` with its text and place; `true` when it holds.
    /// Like every assertion, a NaN or `()` value fails, and a failed assertion does not stop
    /// the script.
    #[rhai_fn(return_raw)]
    pub fn assert_lt(ctx: NativeCallContext, text: &str, value: Dynamic, limit: Dynamic) -> Res<bool> {
        compare(&ctx, text, &value, &limit, "<")
    }
    /// Record the assertion `value <= limit`.
    #[rhai_fn(return_raw)]
    pub fn assert_le(ctx: NativeCallContext, text: &str, value: Dynamic, limit: Dynamic) -> Res<bool> {
        compare(&ctx, text, &value, &limit, "<=")
    }
    /// Record the assertion `value > limit`.
    #[rhai_fn(return_raw)]
    pub fn assert_gt(ctx: NativeCallContext, text: &str, value: Dynamic, limit: Dynamic) -> Res<bool> {
        compare(&ctx, text, &value, &limit, ">")
    }
    /// Record the assertion `value >= limit`.
    #[rhai_fn(return_raw)]
    pub fn assert_ge(ctx: NativeCallContext, text: &str, value: Dynamic, limit: Dynamic) -> Res<bool> {
        compare(&ctx, text, &value, &limit, ">=")
    }
    /// Record the assertion `lo <= value <= hi`.
    #[rhai_fn(return_raw)]
    pub fn assert_between(ctx: NativeCallContext, text: &str, value: Dynamic, lo: Dynamic, hi: Dynamic) -> Res<bool> {
        let x = measured(&value, &format!("assertion '{text}': value"))?;
        let (lo, hi) = (finite(&lo, "assert_between: lo")?, finite(&hi, "assert_between: hi")?);
        record(&ctx, text, x, "in", vec![lo, hi], lo <= x && x <= hi)
    }
    /// Record the assertion `|value − expected| <= tol` (`tol ≥ 0`).
    #[rhai_fn(return_raw)]
    pub fn assert_near(
        ctx: NativeCallContext,
        text: &str,
        value: Dynamic,
        expected: Dynamic,
        tol: Dynamic,
    ) -> Res<bool> {
        let x = measured(&value, &format!("assertion '{text}': value"))?;
        let (e, t) = (finite(&expected, "assert_near: expected")?, finite(&tol, "assert_near: tol")?);
        if t < 0.0 {
            return err(format!("assert_near: tol = {t} must be >= 0"));
        }
        record(&ctx, text, x, "near", vec![e, t], (x - e).abs() <= t)
    }
    /// Record the assertion that `cond` (a bool) is true.
    #[rhai_fn(return_raw)]
    pub fn assert_true(ctx: NativeCallContext, text: &str, cond: Dynamic) -> Res<bool> {
        let Ok(b) = cond.as_bool() else {
            return err(format!("assert_true('{text}', cond): cond must be true or false, got {}", type_of(&cond)));
        };
        record(&ctx, text, f64::from(u8::from(b)), "true", vec![], b)
    }

    /// A key metric for the runner's table and summary.json.
    #[rhai_fn(name = "metric", return_raw)]
    pub fn metric_plain(name: &str, value: Dynamic) -> Res<()> {
        metric(name, value, "")
    }
    /// A key metric with its unit (free text, e.g. `"%"`); a later metric of the same name
    /// replaces it.
    #[rhai_fn(return_raw)]
    pub fn metric(name: &str, value: Dynamic, unit: &str) -> Res<()> {
        let v = measured(&value, &format!("metric '{name}'"))?;
        let (name, unit) = (context::clip(name, MAX_TEXT), context::clip(unit, MAX_TEXT));
        context::with(|c| {
            c.metrics.retain(|m| m.name != name);
            if c.metrics.len() >= c.limits.max_records {
                return err(format!(
                    "metric limit: the script already reported {} metrics, the limit",
                    c.metrics.len()
                ));
            }
            c.metrics.push(Metric { name, value: v, unit });
            Ok(())
        })
    }

    /// `n` equally spaced numbers from `a` to `b`.
    #[rhai_fn(return_raw)]
    pub fn linspace(a: Dynamic, b: Dynamic, n: Dynamic) -> Res<rhai::Array> {
        let (a, b, n) = (finite(&a, "linspace: a")?, finite(&b, "linspace: b")?, int(&n, "linspace: n")?);
        if !(1..=1_000_000).contains(&n) {
            return err(format!("linspace: n = {n} must be in [1, 1000000]"));
        }
        let v: Vec<f64> = (0..n).map(|k| if n == 1 { a } else { a + (b - a) * k as f64 / (n - 1) as f64 }).collect();
        Ok(to_array(&v))
    }

    /// Write a table `DIR/<stem>/name.csv`.
    #[rhai_fn(return_raw)]
    pub fn write_csv(name: &str, header: rhai::Array, columns: rhai::Array) -> Res<String> {
        let name = file_stem(name, "csv")?;
        let header: Vec<String> = header.iter().map(|h| h.to_string()).collect();
        let cols: Vec<Vec<f64>> =
            columns.iter().enumerate().map(|(i, c)| nums(c, &format!("write_csv: column {i}"))).collect::<Res<_>>()?;
        if header.len() != cols.len() {
            return err(format!("write_csv: {} header names but {} columns", header.len(), cols.len()));
        }
        let n = cols.first().map_or(0, Vec::len);
        if let Some((i, c)) = cols.iter().enumerate().find(|(_, c)| c.len() != n) {
            return err(format!("write_csv: column '{}' has {} values, the first has {n}", header[i], c.len()));
        }
        let dir = context::with(|c| c.out_dir.clone());
        torsion_core::output::own_dir(&dir).or_else(|e| err(e.to_string()))?;
        let path = dir.join(format!("{name}.csv"));
        let what = format!("write_csv('{name}')");
        context::claim_output(&path, &what)?;
        let io = |e: csv::Error| Box::<EvalAltResult>::from(format!("write_csv {}: {e}", path.display()));
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&header).map_err(io)?;
        for k in 0..n {
            w.write_record(cols.iter().map(|c| c[k].to_string())).map_err(io)?;
        }
        let bytes = w.into_inner().or_else(|e| err(format!("write_csv {}: {e}", path.display())))?;
        context::charge_output(bytes.len() as u64, &what)?;
        torsion_core::output::write_bytes(&path, torsion_core::output::Replace::Listed, &bytes)
            .or_else(|e| err(format!("write_csv: {e}")))?;
        let p = path.display().to_string();
        context::with(|c| c.outputs.push(p.clone()));
        Ok(p)
    }

    /// Read a CSV with a header row from the script's folder: map column → array of numbers.
    #[rhai_fn(return_raw)]
    pub fn read_csv(path: &str) -> Res<Map> {
        let full = context::resolve_read(path, &format!("read_csv('{path}')"))?;
        let io = |e: csv::Error| Box::<EvalAltResult>::from(format!("read_csv('{path}'): {e}"));
        let mut r = csv::Reader::from_path(&full).map_err(io)?;
        let header: Vec<String> = r.headers().map_err(io)?.iter().map(str::to_string).collect();
        let mut cols: Vec<rhai::Array> = vec![rhai::Array::new(); header.len()];
        for (line, rec) in r.records().enumerate() {
            let rec = rec.map_err(io)?;
            for (i, f) in rec.iter().enumerate().take(header.len()) {
                let x: f64 = f.trim().parse().or_else(|_| {
                    err(format!("read_csv('{path}'): row {}, column '{}': '{f}' is not a number", line + 2, header[i]))
                })?;
                cols[i].push(Dynamic::from_float(x));
            }
        }
        Ok(header.into_iter().zip(cols).map(|(h, c)| (h.into(), c.into())).collect())
    }

    /// A new figure `DIR/<stem>/name.svg`.
    #[rhai_fn(return_raw)]
    pub fn figure(name: &str, title: &str) -> Res<Figure> {
        Ok(Figure(FigureData {
            name: file_stem(name, "figure")?,
            title: title.into(),
            x_label: "time [s]".into(),
            y_label: String::new(),
            lines: vec![],
        }))
    }

    /// The paper-style speed figure: reference, motor speed, load speed vs time.
    #[rhai_fn(return_raw)]
    pub fn plot_speeds(r: Run, name: &str, title: &str) -> Res<String> {
        let mut f = FigureData {
            name: file_stem(name, "figure")?,
            title: title.into(),
            x_label: "time [s]".into(),
            y_label: "speed [rad/s]".into(),
            lines: vec![],
        };
        for (alias, label) in [("w_ref", "reference"), ("w_m", "motor speed"), ("w_l", "load speed")] {
            if let Ok(s) = r.series(alias) {
                f.lines.push(Line { label: label.into(), x: s.t.to_vec(), y: s.y.to_vec() });
            }
        }
        if f.lines.is_empty() {
            return err(format!("plot_speeds: run '{}' records none of w_ref, w_m, w_l", r.name));
        }
        save_figure(&f)
    }

    /// Start a progress bar of `n` steps (shown on a terminal).
    #[rhai_fn(return_raw)]
    pub fn progress(n: Dynamic, label: &str) -> Res<()> {
        let n = int(&n, "progress: n")?.max(0) as u64;
        context::with(|c| {
            if let Some(b) = c.bar.take() {
                b.finish_and_clear();
            }
            if c.show_progress {
                let b = indicatif::ProgressBar::new(n);
                if let Ok(st) = indicatif::ProgressStyle::with_template("  {msg} [{bar:30}] {pos}/{len} {elapsed}") {
                    b.set_style(st.progress_chars("=> "));
                }
                b.set_message(label.to_string());
                c.bar = Some(b);
            }
        });
        Ok(())
    }
    /// Advance the progress bar by one.
    pub fn tick() {
        context::with(|c| {
            if let Some(b) = &c.bar {
                b.inc(1)
            }
        });
    }
}

/// Register `StepInfo`, `Oscillation`, `Figure` and the report functions with `e`.
pub fn register(e: &mut Engine) {
    e.build_type::<ScriptStepInfo>().build_type::<ScriptOscillation>().build_type::<Figure>();
    e.register_global_module(exported_module!(report_api).into());
}
