//! The rhai engine with torsion's script API (`docs/scripting.md`).
//!
//! - [`system`]: `system(h)`, `System` (a description of a co-simulation), `Run`, `Series`;
//! - [`mod@bench`]: `bench(m, n)`, `bench_system(...)` (the 000 test bench);
//! - [`design`]: the design functions of both papers (`design_ip`, `pi_place`, `j1`, ...);
//! - [`commission`]: `design(plant, controller, opts)`, the one-command design of `torsion design`;
//! - [`identify`]: `identify(t, u, y, opts)`, the two-mass plant from a record (issue 20);
//! - [`report`]: metrics, assertions, key metrics, files, figures, progress;
//! - [`study`]: `sweep`, `monte_carlo` and their result `Table` (parallel, sharded).
//!
//! Every API function checks its arguments and returns a script error (with the call's line and
//! column) instead of panicking.

pub mod bench;
pub mod commission;
pub mod design;
pub mod fmi;
pub mod identify;
pub mod report;
pub mod study;
pub mod system;

use rhai::{Dynamic, Engine, EvalAltResult, Map, Position};

/// Result type of API functions.
pub type Res<T> = Result<T, Box<EvalAltResult>>;

/// Engine limits (sandbox).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineLimits {
    /// rhai operations per script (default 50 000 000).
    pub max_operations: u64,
    /// Depth of nested function calls (default 64).
    pub max_call_levels: usize,
    /// Expression nesting depth at global level and inside functions (default 64, 32).
    pub max_expr_depth: (usize, usize),
    /// Bytes of one string (default 1 MiB).
    pub max_string_size: usize,
    /// Items of one array, nested arrays included (default 1 000 000).
    pub max_array_size: usize,
    /// Entries of one object map (default 10 000).
    pub max_map_size: usize,
}

impl Default for EngineLimits {
    fn default() -> Self {
        EngineLimits {
            max_operations: 50_000_000,
            max_call_levels: 64,
            max_expr_depth: (64, 32),
            max_string_size: 1 << 20,
            max_array_size: 1_000_000,
            max_map_size: 10_000,
        }
    }
}

/// A script error with no position (rhai fills in the call's position).
pub fn err<T>(msg: impl std::fmt::Display) -> Res<T> {
    Err(Box::new(EvalAltResult::ErrorRuntime(msg.to_string().into(), Position::NONE)))
}

/// `prefix: message`, unless `message` already starts with `prefix` (no doubled
/// `instance 'p' (TwoMass): instance 'p' (TwoMass): ...`).
pub fn prefixed(prefix: &str, message: impl std::fmt::Display) -> String {
    let m = message.to_string();
    if m.starts_with(prefix) {
        m
    } else {
        format!("{prefix}: {m}")
    }
}

/// The smallest (`what = "min"`) or largest (`"max"`) value of series `name` (`t`, `y`); a NaN
/// in it is an error naming its time (a NaN has no order: skipping it would hide it).
pub fn extreme(name: &str, t: &[f64], y: &[f64], what: &str) -> Res<f64> {
    if let Some(k) = y.iter().position(|v| v.is_nan()) {
        return err(format!(
            "{what}(): series '{name}' has NaN at t = {} s (sample {k}); {what} of a series with NaN is undefined",
            torsion_core::fmt_num(t.get(k).copied().unwrap_or(f64::NAN))
        ));
    }
    let fold = if what == "min" { f64::min } else { f64::max };
    let start = if what == "min" { f64::INFINITY } else { f64::NEG_INFINITY };
    Ok(y.iter().copied().fold(start, fold))
}

/// Name of a value's type as a script author sees it.
pub fn type_of(d: &Dynamic) -> String {
    let n = d.type_name();
    n.rsplit("::").next().unwrap_or(n).to_string()
}

/// A number (float or integer) argument. Values travel as `f64`: an integer that `f64` cannot
/// hold exactly (beyond ±2^53, e.g. 2^53 + 1 for an Int64 parameter) is refused, never rounded.
pub fn num(d: &Dynamic, what: &str) -> Res<f64> {
    if let Ok(x) = d.as_float() {
        return Ok(x);
    }
    if let Ok(i) = d.as_int() {
        if (i as f64) as i128 != i as i128 {
            return err(format!(
                "{what} = {i} cannot be given exactly: values travel as f64, which holds every integer in \
                 [-9007199254740992, 9007199254740992] (±2^53) but not this one (it would become {})",
                (i as f64) as i128
            ));
        }
        return Ok(i as f64);
    }
    err(format!("{what} must be a number, got {} ({d})", type_of(d)))
}

/// A finite number argument.
pub fn finite(d: &Dynamic, what: &str) -> Res<f64> {
    let x = num(d, what)?;
    if x.is_finite() {
        Ok(x)
    } else {
        err(format!("{what} = {} must be finite", torsion_core::fmt_num(x)))
    }
}

/// An integer argument (a float with an integral value is accepted).
pub fn int(d: &Dynamic, what: &str) -> Res<i64> {
    if let Ok(i) = d.as_int() {
        return Ok(i);
    }
    if let Ok(x) = d.as_float() {
        if x.fract() == 0.0 && x.abs() < 9e15 {
            return Ok(x as i64);
        }
        return err(format!("{what} must be an integer, got {}", torsion_core::fmt_num(x)));
    }
    err(format!("{what} must be an integer, got {} ({d})", type_of(d)))
}

/// An array of numbers.
pub fn nums(d: &Dynamic, what: &str) -> Res<Vec<f64>> {
    let Some(a) = d.read_lock::<rhai::Array>() else {
        return err(format!("{what} must be an array of numbers, got {}", type_of(d)));
    };
    a.iter().enumerate().map(|(i, x)| num(x, &format!("{what}[{i}]"))).collect()
}

/// Numbers to a script array.
pub fn to_array(v: &[f64]) -> rhai::Array {
    v.iter().map(|&x| Dynamic::from_float(x)).collect()
}

/// `(name, number)` pairs to a script map.
pub fn fmap(pairs: &[(&str, f64)]) -> Map {
    pairs.iter().map(|(k, v)| ((*k).into(), Dynamic::from_float(*v))).collect()
}

/// Check that an option map only has the names in `allowed`.
pub fn check_options(opts: &Map, what: &str, allowed: &[&str]) -> Res<()> {
    for k in opts.keys() {
        if !allowed.contains(&k.as_str()) {
            return err(format!("{what}: unknown option '{k}'; accepted: {}", allowed.join(", ")));
        }
    }
    Ok(())
}

/// Optional numeric option.
pub fn opt_num(opts: &Map, name: &str, what: &str) -> Res<Option<f64>> {
    opts.get(name).map(|d| finite(d, &format!("{what}: option '{name}'"))).transpose()
}

/// Optional boolean option.
pub fn opt_bool(opts: &Map, name: &str, what: &str) -> Res<Option<bool>> {
    match opts.get(name) {
        None => Ok(None),
        Some(d) => d
            .as_bool()
            .map(Some)
            .or_else(|_| err(format!("{what}: option '{name}' must be true or false, got {}", type_of(d)))),
    }
}

/// The sandboxed engine with the whole API registered.
pub fn engine(limits: &EngineLimits) -> Engine {
    let per_value = !crate::context::has_memory_probe();
    let mut e = Engine::new();
    e.set_max_operations(limits.max_operations)
        .set_max_call_levels(limits.max_call_levels)
        .set_max_expr_depths(limits.max_expr_depth.0, limits.max_expr_depth.1)
        // with a heap counter, the memory limit replaces the per-value limits (their checks are O(n) per change)
        .set_max_string_size(if per_value { limits.max_string_size } else { 0 })
        .set_max_array_size(if per_value { limits.max_array_size } else { 0 })
        .set_max_map_size(if per_value { limits.max_map_size } else { 0 })
        .set_strict_variables(true)
        .set_fail_on_invalid_map_property(true);
    // no file access through `import`
    e.set_module_resolver(rhai::module_resolvers::DummyModuleResolver::new());
    e.on_print(crate::context::push_log);
    e.on_debug(|s, _, pos| crate::context::push_log(&format!("[debug {pos}] {s}")));
    // the memory limit: after every operation; the wall-time limit: every 1024 operations
    e.on_progress(|ops| {
        if crate::context::over_memory() {
            Some(Dynamic::from("memory limit"))
        } else {
            (ops % 1024 == 0 && crate::context::timed_out()).then(|| Dynamic::from("time limit"))
        }
    });
    system::register(&mut e);
    bench::register(&mut e);
    design::register(&mut e);
    commission::register(&mut e);
    report::register(&mut e);
    fmi::register(&mut e);
    study::register(&mut e);
    identify::register(&mut e);
    e
}
