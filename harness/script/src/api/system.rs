//! `system(h)`, `load_system(path)`, the `System` handle, `Run` results and `Series`.
//!
//! A script `System` is a thin handle on a [`SystemDesc`]: every `add`, `set`, `connect`,
//! `rate`, `record` and `at` edits a copy of the description and checks it by replaying it
//! into a [`torsion_master::SystemBuilder`] ([`SystemDesc::check_edit`], the master's own
//! checks; an FMU is checked against its model description, not instantiated), so a mistake is reported at its own line and the description is left as it was;
//! `coupling` and `every` check only their own argument (no value of either can make a
//! description that checked fail) and assign it. `run` builds the system from the description ([`SystemDesc::simulate`]), runs
//! `0 → t_end` and writes the recorder's CSV; `save` writes the description as JSON.

use super::{err, finite, int, nums, to_array, type_of, Res};
use crate::context;
use rhai::{CustomType, Dynamic, Engine, Map, TypeBuilder};
use std::rc::Rc;
use torsion_blocks::{Arg, Args};
use torsion_master::{Change, Connection, Coupling, Error, InstanceDesc, Kind, Params, Record, SystemDesc};

/// The script's `System`: a handle on a description.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    /// The description, checked after every edit.
    pub desc: SystemDesc,
    /// The host process of the description's isolated FMUs while it is edited.
    pub hosts: Hosts,
    /// The FMUs its runs loaded, kept for the next run.
    pub fmus: Loaded,
}

/// The opened FMUs of a script `System`'s in-process FMU instances ([`SystemDesc::open_fmus`]),
/// kept from one `run` to the next and through every edit (shared by the system's copies): a
/// run makes new instances of the FMUs, it does not unpack and load them again. Not part of
/// the value (every two compare equal).
#[derive(Clone, Default)]
pub struct Loaded(Rc<std::cell::RefCell<Vec<std::sync::Arc<torsion_fmu::Fmu>>>>);

impl Loaded {
    /// Keep the FMUs of `desc` (opened now if not loaded yet; an FMU no longer in `desc`, or whose
    /// file changed, is let go).
    pub fn keep(&self, desc: &SystemDesc) {
        let fmus = desc.open_fmus();
        *self.0.borrow_mut() = fmus;
    }

    /// The FMUs kept.
    pub fn fmus(&self) -> Vec<std::sync::Arc<torsion_fmu::Fmu>> {
        self.0.borrow().clone()
    }
}

impl std::fmt::Debug for Loaded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.0.borrow().iter().map(|m| m.path())).finish()
    }
}

impl PartialEq for Loaded {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The host of a script `System`'s isolated FMUs for the checks of its edits: one process,
/// with the FMUs loaded once, for all the edits of the system and its copies (not one per
/// edit); a run or a study builds its systems with hosts of their own. Not part of the
/// value (every two compare equal).
#[derive(Debug, Clone)]
pub struct Hosts(pub torsion_fmu::isolate::Group);

impl Default for Hosts {
    fn default() -> Self {
        Hosts(torsion_fmu::isolate::Group::new(&Default::default()))
    }
}

impl PartialEq for Hosts {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The message of a description error without the JSON path of [`Error::At`] (a script
/// error already carries the line of the call that made it).
fn plain(e: Error) -> String {
    match e {
        Error::At { source, .. } => plain(*source),
        e => e.to_string(),
    }
}

/// A file stem for an output: letters, digits, `_`, `-`, `.`, not starting with `.`.
pub fn file_stem(name: &str, what: &str) -> Res<String> {
    let ok = !name.is_empty()
        && name.len() <= 100
        && !name.starts_with('.')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
    if ok {
        Ok(name.to_string())
    } else {
        err(format!(
            "{what} name '{name}' is not allowed: use 1-100 letters, digits, '_', '-', '.' (not first); files are written only into the script's output folder"
        ))
    }
}

impl System {
    /// `system(h)`: an empty description with base step `h` (s), finite and > 0.
    pub fn new(h: f64) -> Res<Self> {
        if !(h.is_finite() && h > 0.0) {
            return err(format!("system(h): base step h = {h} must be finite and > 0 (s)"));
        }
        Ok(System { desc: SystemDesc::new(h), hosts: Hosts::default(), fmus: Loaded::default() })
    }

    /// A handle on `desc` after checking it.
    pub fn from_desc(desc: SystemDesc) -> Res<Self> {
        desc.check_edit().or_else(|e| err(plain(e)))?;
        Ok(System { desc, hosts: Hosts::default(), fmus: Loaded::default() })
    }

    /// Apply `edit` to a copy of the description; keep it only if the copy checks.
    fn edit(&mut self, what: &str, edit: impl FnOnce(&mut SystemDesc) -> Res<()>) -> Res<()> {
        let mut d = self.desc.clone();
        edit(&mut d)?;
        d.check_edit().or_else(|e| err(format!("{what}: {}", plain(e))))?;
        self.desc = d;
        Ok(())
    }

    fn index(&self, name: &str) -> Res<usize> {
        self.desc.index(name).or_else(|e| err(plain(e)))
    }

    /// Add an instance; `params` mixes parameters (numbers) and structural arguments.
    pub fn add(&mut self, name: &str, kind: &str, params: &Map) -> Res<()> {
        let info = match torsion_blocks::kinds().iter().find(|k| k.kind == kind) {
            Some(i) => i,
            None => {
                let known: Vec<_> = torsion_blocks::kinds().iter().map(|k| k.kind).collect();
                return err(format!("unknown block kind '{kind}'; known kinds: {}", known.join(", ")));
            }
        };
        let mut args = Args::new();
        let mut ps = Params::default();
        for (k, v) in params {
            let k = k.as_str();
            if info.structural.iter().any(|(n, _)| *n == k) {
                args.insert(k.to_string(), to_arg(v, &format!("structural argument '{k}' of '{name}' ({kind})"))?);
            } else {
                let what = format!("parameter '{k}' of '{name}' ({kind})");
                let x = if let Ok(b) = v.as_bool() { f64::from(u8::from(b)) } else { super::num(v, &what)? };
                ps.set(k, x);
            }
        }
        context::sandbox_args(name, &mut args)?; // reads only inside the sandbox (docs/reliability.md)
        let inst = InstanceDesc { params: ps, args, ..InstanceDesc::block(name, kind) };
        self.edit(&format!("add('{name}', '{kind}')"), |d| {
            d.instances.push(inst);
            Ok(())
        })
    }

    /// Add an instance of the FMU file `path` (relative to the script's folder, inside it, or
    /// where `--allow-read` allows); `params` sets parameters and start values by name;
    /// `options`: `isolate` (bool: a host process of its own), `call_timeout` (s), `strict`
    /// (bool: the FMU ending the simulation is an error of the run), and `interface`
    /// (`"co-simulation"`, `"model-exchange"`) with the Model Exchange solver's `solver`, `rtol`,
    /// `atol`, `max_step` ([`torsion_master::desc::FmuInterface::parse`]).
    pub fn add_fmu_with(&mut self, name: &str, path: &str, params: &Map, options: &Map) -> Res<()> {
        let (mut isolate, mut call_timeout, mut strict) = (false, None, false);
        let mut me = torsion_master::desc::FmuInterfaceText::default();
        let text = |k: &str, v: &Dynamic| {
            v.clone().into_string().or_else(|_| err(format!("add_fmu('{name}'): {k} must be a string")))
        };
        for (k, v) in options {
            match k.as_str() {
                "isolate" => {
                    isolate =
                        v.as_bool().or_else(|_| err(format!("add_fmu('{name}'): isolate must be true or false")))?
                }
                "strict" => {
                    strict = v.as_bool().or_else(|_| err(format!("add_fmu('{name}'): strict must be true or false")))?
                }
                "call_timeout" => {
                    let s = super::num(v, &format!("call_timeout of '{name}' (FMU {path})"))?;
                    if !(s.is_finite() && s > 0.0 && s <= torsion_master::desc::MAX_CALL_TIMEOUT) {
                        return err(format!(
                            "add_fmu('{name}'): call_timeout = {s} s is outside (0, {}] s",
                            torsion_master::desc::MAX_CALL_TIMEOUT
                        ));
                    }
                    call_timeout = Some(s);
                }
                "interface" => me.interface = Some(text(k, v)?),
                "solver" => me.solver = Some(text(k, v)?),
                "rtol" => me.rtol = Some(super::num(v, &format!("rtol of '{name}' (FMU {path})"))?),
                "atol" => me.atol = Some(super::num(v, &format!("atol of '{name}' (FMU {path})"))?),
                "max_step" => me.max_step = Some(super::num(v, &format!("max_step of '{name}' (FMU {path})"))?),
                other => {
                    return err(format!(
                        "add_fmu('{name}'): unknown option '{other}'; options: isolate, call_timeout, strict, \
                         interface, solver, rtol, atol, max_step"
                    ))
                }
            }
        }
        let interface =
            torsion_master::desc::FmuInterface::parse(&me).or_else(|e| err(format!("add_fmu('{name}'): {e}")))?;
        self.add_fmu_inst(name, path, params, (isolate, call_timeout, strict), interface)
    }

    /// [`System::add_fmu_with`] without options.
    pub fn add_fmu(&mut self, name: &str, path: &str, params: &Map) -> Res<()> {
        self.add_fmu_inst(name, path, params, (false, None, false), Default::default())
    }

    /// `options`: `(isolate, call_timeout, strict)`.
    fn add_fmu_inst(
        &mut self,
        name: &str,
        path: &str,
        params: &Map,
        options: (bool, Option<f64>, bool),
        interface: torsion_master::desc::FmuInterface,
    ) -> Res<()> {
        let (isolate, call_timeout, strict) = options;
        let full = context::readable(path, "add_fmu")?;
        let mut ps = Params::default();
        for (k, v) in params {
            let what = format!("parameter '{k}' of '{name}' (FMU {path})");
            let x = if let Ok(b) = v.as_bool() { f64::from(u8::from(b)) } else { super::num(v, &what)? };
            ps.set(k, x);
        }
        let kind = Kind::Fmu(full.to_string_lossy().into_owned());
        let inst = InstanceDesc {
            name: name.to_string(),
            kind,
            args: Args::new(),
            params: ps,
            rate: None,
            isolate,
            call_timeout,
            strict,
            interface,
        };
        self.edit(&format!("add_fmu('{name}', '{path}')"), |d| {
            d.instances.push(inst);
            Ok(())
        })
    }

    /// Set a parameter or an input's start value (checked by instantiating; a connected
    /// input is refused: the connection would overwrite it).
    pub fn set(&mut self, path: &str, x: f64) -> Res<()> {
        let (i, v) = split(path)?;
        let i = self.index(i)?;
        self.edit(&format!("set('{path}')"), |d| {
            d.instances[i].params.set(v, x);
            Ok(())
        })
    }

    /// The value a parameter has in the description (set, or the block's start value); an FMU
    /// variable of a type the importer cannot exchange is refused with the reason.
    pub fn get(&self, path: &str) -> Res<f64> {
        split(path)?;
        self.desc.param_value(path).or_else(|e| err(plain(e)))
    }

    /// Connect output `src` to input `dst` (`instance.variable`), checked by the master.
    pub fn connect(&mut self, src: &str, dst: &str) -> Res<()> {
        self.edit(&format!("connect('{src}', '{dst}')"), |d| {
            d.connections.push(Connection { from: src.to_string(), to: dst.to_string() });
            Ok(())
        })
    }

    /// Step instance `name` every `m` base steps, `m` an integer in `[1, 1000000]`.
    pub fn rate(&mut self, name: &str, m: i64) -> Res<()> {
        let i = self.index(name)?;
        if !(1..=1_000_000).contains(&m) {
            return err(format!("rate('{name}', {m}): the step multiple must be an integer in [1, 1000000]"));
        }
        self.edit(&format!("rate('{name}', {m})"), |d| {
            d.instances[i].rate = Some(m as u32);
            Ok(())
        })
    }

    /// `coupling(mode)`: `"gauss_seidel"` or `"jacobi"`.
    pub fn set_coupling(&mut self, mode: &str) -> Res<()> {
        self.desc.coupling = match mode {
            "gauss_seidel" => Coupling::GaussSeidel,
            "jacobi" => Coupling::Jacobi,
            _ => return err(format!("coupling '{mode}' is unknown; use \"gauss_seidel\" or \"jacobi\"")),
        };
        Ok(())
    }

    /// Record variable `path` (`instance.variable`) as column `alias` of every run.
    pub fn record(&mut self, path: &str, alias: &str) -> Res<()> {
        split(path)?;
        self.edit(&format!("record('{path}', '{alias}')"), |d| {
            d.recording.vars.push(Record { path: path.to_string(), alias: alias.to_string() });
            Ok(())
        })
    }

    /// `every(n)`: record every `n`-th base step (first and last always), `n ≥ 1`.
    pub fn set_every(&mut self, n: i64) -> Res<()> {
        if n < 1 {
            return err(format!("every({n}): the decimation must be >= 1"));
        }
        self.desc.recording.every = n as u64;
        Ok(())
    }

    /// A scripted change: at time `t` (s, on the base-step grid) set `path` to `value`.
    pub fn at(&mut self, t: f64, path: &str, value: f64) -> Res<()> {
        split(path)?;
        let h = self.desc.base_step;
        if let Err(e) = self.desc.steps_to(t) {
            if t != self.desc.start_time {
                return err(format!("at({t}, '{path}'): {} (h = {h} s)", plain(e)));
            }
        }
        self.edit(&format!("at({t}, '{path}')"), |d| {
            d.changes.push(Change { t, path: path.to_string(), value });
            Ok(())
        })
    }

    /// Write the description as JSON into the script's output folder (`name.json`).
    pub fn save(&self, name: &str) -> Res<String> {
        let Some(stem) = name.strip_suffix(".json") else {
            return err(format!("save('{name}'): the file name must end in .json"));
        };
        file_stem(stem, "save: file")?;
        let dir = context::with(|c| c.out_dir.clone());
        torsion_core::output::own_dir(&dir).or_else(|e| err(e.to_string()))?;
        let path = dir.join(name);
        context::claim_output(&path, &format!("save('{name}')"))?;
        self.desc.relocated(&dir).save(&path).or_else(|e| err(plain(e)))?;
        context::with(|c| c.outputs.push(path.display().to_string()));
        context::charge_output(std::fs::metadata(&path).map_or(0, |m| m.len()), &format!("save('{name}')"))?;
        Ok(path.display().to_string())
    }

    /// Export the system as an SSP archive into the script's output folder (`name.ssp`, docs/ssp.md).
    pub fn export_ssp(&self, name: &str) -> Res<String> {
        let Some(stem) = name.strip_suffix(".ssp") else {
            return err(format!("export_ssp('{name}'): the file name must end in .ssp"));
        };
        file_stem(stem, "export_ssp: file")?;
        let dir = context::with(|c| c.out_dir.clone());
        let path = dir.join(name);
        let what = format!("export_ssp('{name}')");
        context::claim_output(&path, &what)?;
        torsion_ssp::export(&self.desc, &path, &torsion_ssp::ExportOptions::default())
            .or_else(|e| err(format!("{what}: {e}")))?;
        context::charge_output(std::fs::metadata(&path).map_or(0, |m| m.len()), &what)?;
        context::with(|c| c.outputs.push(path.display().to_string()));
        Ok(path.display().to_string())
    }

    /// Read a description file (relative to the script's folder, inside it) and check it;
    /// a `.ssp` archive is imported (docs/ssp.md).
    pub fn load(path: &str) -> Res<Self> {
        let full = context::readable(path, "load_system")?;
        if path.ends_with(".ssp") {
            let desc = torsion_ssp::import(&full).or_else(|e| err(format!("load_system('{path}'): {e}")))?;
            return Ok(System { desc, hosts: Hosts::default(), fmus: Loaded::default() });
        }
        // Every file the description references obeys the script's read sandbox, like
        // `add_fmu` and `Table` (one resolver: relative to the description's folder), before
        // any of them is opened.
        let desc = SystemDesc::load_with(&full, |at, p| {
            context::resolve_read(&p.to_string_lossy(), at).map_err(|e| e.to_string())
        })
        .or_else(|e| err(format!("load_system('{path}'): {}", plain(e))))?;
        Ok(System { desc, hosts: Hosts::default(), fmus: Loaded::default() })
    }

    /// Build, run `0 → t_end`, write `<name>.csv` into the script's output folder.
    pub fn run(&self, t_end: f64, name: Option<&str>) -> Res<Run> {
        let limits = context::with(|c| c.limits);
        let d = &self.desc;
        if !(t_end.is_finite() && t_end > 0.0) {
            return err(format!("run(t_end): t_end = {t_end} must be finite and > 0 (s)"));
        }
        let steps =
            d.steps_to(t_end).or_else(|e| err(format!("run({t_end}): {} (h = {} s)", plain(e), d.base_step)))?;
        if steps > limits.max_steps {
            return err(format!(
                "run({t_end}) with h = {} takes {steps} base steps, more than the limit {}",
                d.base_step, limits.max_steps
            ));
        }
        let values = (steps as f64 / d.recording.every as f64 + 1.0) * (d.recording.vars.len() as f64 + 1.0);
        if values > limits.max_values as f64 {
            return err(format!(
                "run({t_end}) would record {values} values, more than the limit {}; record fewer variables or use every(n)",
                limits.max_values
            ));
        }
        if d.recording.vars.is_empty() {
            return err("run: nothing is recorded; call record(path, alias) first");
        }
        let name = match name {
            Some(n) => file_stem(n, "run")?,
            None => context::with(|c| format!("run{}", c.runs + 1)),
        };
        let (deadline, timeout) = context::with(|c| (c.deadline, c.limits.timeout));
        if compiled() {
            return self.run_compiled(t_end, name, deadline, timeout);
        }
        // The FMUs stay loaded for the next run; `simulate` makes its instances of these.
        self.fmus.keep(d);
        let mut progress = None;
        let show = context::with(|c| c.show_progress) && steps >= 200_000;
        let sim = d.simulate(t_end, |b| {
            // The script's time limit holds inside the run (the engine's hook does not see it).
            if let Some(deadline) = deadline {
                b.observe(torsion_master::FnObserver(move |k: u64, _t: f64, _v: &torsion_master::SystemView<'_>| {
                    #[allow(clippy::manual_is_multiple_of)] // u64::is_multiple_of needs Rust 1.87 (workspace: 1.85)
                    if k % 1024 == 0 && std::time::Instant::now() >= deadline {
                        return Err(Error::Other(context::timeout_message(timeout)));
                    }
                    Ok(())
                }));
            }
            if !show {
                return;
            }
            // a progress bar for long runs (terminal only), updated every 10 000 base steps
            let bar = indicatif::ProgressBar::new(steps);
            if let Ok(st) = indicatif::ProgressStyle::with_template("  run {msg} [{bar:30}] {percent}% {elapsed}") {
                bar.set_style(st.progress_chars("=> "));
            }
            bar.set_message(name.clone());
            progress = Some(bar.clone());
            b.observe(torsion_master::FnObserver(move |k: u64, _t: f64, _v: &torsion_master::SystemView<'_>| {
                #[allow(clippy::manual_is_multiple_of)] // u64::is_multiple_of needs Rust 1.87 (workspace: 1.85)
                if k % 10_000 == 0 {
                    bar.set_position(k);
                }
                Ok(())
            }));
        });
        if let Some(bar) = progress {
            bar.finish_and_clear();
        }
        let sim = sim.or_else(|e| err(format!("run '{name}': {}", plain(e))))?;
        for w in &sim.warnings {
            eprintln!("warning: run '{name}': {w}");
        }
        if let Some(e) = &sim.result.ended {
            eprintln!("note: run '{name}': {e}; the run ended there (rows up to t = {} s)", torsion_core::Num(e.time));
            context::with(|c| c.ended.push(context::EndedRun::new(&name, e)));
        }
        self.write_run(name, &sim.recorder, sim.result.wall.as_secs_f64(), sim.result.ended.map(Rc::new))
    }

    /// `run` under `torsion run --compiled`: the description's generated code
    /// (`torsion_codegen::compiled`, built once per structure), the same recorder and CSV.
    fn run_compiled(
        &self,
        t_end: f64,
        name: String,
        deadline: Option<std::time::Instant>,
        timeout: std::time::Duration,
    ) -> Res<Run> {
        use torsion_codegen::compiled::{self, Stop};
        let start = std::time::Instant::now();
        let rec = compiled::Cache::default_dir()
            .map_err(Stop::Error)
            .and_then(|cache| compiled::simulate_until(&self.desc, t_end, &cache, deadline))
            .map(|(rec, _)| rec)
            .or_else(|e| match e {
                Stop::Deadline => err(format!("run '{name}': {}", context::timeout_message(timeout))),
                Stop::Error(e) => err(format!("run '{name}' (compiled): {e}")),
            })?;
        self.write_run(name, &rec, start.elapsed().as_secs_f64(), None)
    }

    /// Write the CSV of a run's recorder into the script's output folder and make the `Run`.
    fn write_run(
        &self,
        name: String,
        rec: &torsion_master::Recorder,
        wall: f64,
        ended: Option<Rc<torsion_master::Ended>>,
    ) -> Res<Run> {
        let d = &self.desc;
        let dir = context::with(|c| {
            c.runs += 1;
            c.out_dir.clone()
        });
        torsion_core::output::own_dir(&dir).or_else(|e| err(e.to_string()))?;
        let path = dir.join(format!("{name}.csv"));
        context::claim_output(&path, &format!("run '{name}'"))?; // unique names, no foreign file, run limit
        rec.write_csv(&path).or_else(err)?;
        context::with(|c| c.outputs.push(path.display().to_string()));
        context::charge_output(std::fs::metadata(&path).map_or(0, |m| m.len()), &format!("run '{name}'"))?;
        let time = Rc::new(rec.time().to_vec());
        let cols = d
            .recording
            .vars
            .iter()
            .map(|r| (r.alias.clone(), Rc::new(rec.series(&r.alias).unwrap_or_default().to_vec())))
            .collect();
        Ok(Run { name, time, cols: Rc::new(cols), csv: path.display().to_string(), wall, ended })
    }
}

static COMPILED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Run every `sys.run` and every study of the scripts from now on by the system's generated code
/// (`torsion run --compiled`; docs/codegen.md): the same CSVs and tables, or an error naming what
/// the generated code does not support (an FMU, a block kind) or that no Rust toolchain was found.
pub fn set_compiled(on: bool) {
    COMPILED.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// Whether [`set_compiled`] is on.
pub fn compiled() -> bool {
    COMPILED.load(std::sync::atomic::Ordering::Relaxed)
}

fn split(path: &str) -> Res<(&str, &str)> {
    torsion_master::split_path(path).or_else(|e| err(plain(e)))
}

fn to_arg(v: &Dynamic, what: &str) -> Res<Arg> {
    if let Ok(x) = super::num(v, what) {
        return Ok(Arg::Num(x));
    }
    if let Ok(s) = v.clone().into_string() {
        return Ok(Arg::Text(s));
    }
    if let Some(a) = v.read_lock::<rhai::Array>() {
        let mut pts = Vec::with_capacity(a.len());
        for (i, p) in a.iter().enumerate() {
            let xy = nums(p, &format!("{what}[{i}]"))?;
            if xy.len() != 2 {
                return err(format!("{what}[{i}] must be a point [x, y], got {} numbers", xy.len()));
            }
            pts.push((xy[0], xy[1]));
        }
        return Ok(Arg::Table(pts));
    }
    err(format!("{what} must be a number, a string or an array of [x, y] points, got {}", type_of(v)))
}

/// The result of one run.
#[derive(Debug, Clone)]
pub struct Run {
    /// Name of the run: as given, or `run<N>` (the script's N-th run); the CSV's file stem.
    pub name: String,
    /// Times of the recorded rows (s).
    pub time: Rc<Vec<f64>>,
    /// `(alias, values)` per recorded variable, in recording order, one value per time.
    pub cols: Rc<Vec<(String, Rc<Vec<f64>>)>>,
    /// Path of the CSV written, `<out>/<name>.csv`.
    pub csv: String,
    /// Wall-clock time of the simulation (s).
    pub wall: f64,
    /// An instance ended the simulation before `t_end` (an FMU's request).
    pub ended: Option<Rc<torsion_master::Ended>>,
}

impl Run {
    /// The recorded column `alias` as a series named `alias`; error: the recorded aliases.
    pub fn series(&self, alias: &str) -> Res<Series> {
        match self.cols.iter().find(|(a, _)| a == alias) {
            Some((a, y)) => Ok(Series { name: a.clone(), t: self.time.clone(), y: y.clone() }),
            None => err(format!(
                "run '{}' has no series '{alias}'; recorded: {}",
                self.name,
                self.cols.iter().map(|(a, _)| a.as_str()).collect::<Vec<_>>().join(", ")
            )),
        }
    }
}

/// A time series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Name, used in error messages (a run's alias, or as given).
    pub name: String,
    /// Times (s), non-decreasing.
    pub t: Rc<Vec<f64>>,
    /// Values, one per time.
    pub y: Rc<Vec<f64>>,
}

impl Series {
    /// `series(name, t, y)`: `t` and `y` of one length, `t` non-decreasing.
    pub fn new(name: &str, t: Vec<f64>, y: Vec<f64>) -> Res<Self> {
        if t.len() != y.len() {
            return err(format!("series '{name}': {} times but {} values", t.len(), y.len()));
        }
        if t.windows(2).any(|w| w[1] < w[0] || w[1].is_nan() || w[0].is_nan()) {
            return err(format!("series '{name}': times must be non-decreasing"));
        }
        Ok(Series { name: name.to_string(), t: Rc::new(t), y: Rc::new(y) })
    }
    fn nonempty(&self, what: &str) -> Res<()> {
        if self.y.is_empty() {
            return err(format!("{what}: series '{}' is empty (check the window)", self.name));
        }
        Ok(())
    }
    /// The samples with `t0 ≤ t ≤ t1` (within 1e-9 relative of `t1`); an empty window is an error.
    pub fn window(&self, t0: f64, t1: f64) -> Res<Series> {
        if t0.is_nan() || t1.is_nan() || t0 > t1 {
            return err(format!("window({t0}, {t1}): need t0 <= t1"));
        }
        let eps = 1e-9 * t1.abs().max(1e-9);
        let idx: Vec<usize> = (0..self.t.len()).filter(|&k| self.t[k] >= t0 - eps && self.t[k] <= t1 + eps).collect();
        let s = Series {
            name: self.name.clone(),
            t: Rc::new(idx.iter().map(|&k| self.t[k]).collect()),
            y: Rc::new(idx.iter().map(|&k| self.y[k]).collect()),
        };
        s.nonempty(&format!("window({t0}, {t1})"))?;
        Ok(s)
    }
    /// The value at time `t`, linearly interpolated; `t` within the series' time range.
    pub fn at(&self, t: f64) -> Res<f64> {
        self.nonempty("at")?;
        let (ts, ys) = (&self.t, &self.y);
        let n = ts.len();
        if !(t >= ts[0] && t <= ts[n - 1]) {
            return err(format!("at({t}): outside the series' time range [{}, {}]", ts[0], ts[n - 1]));
        }
        let k = ts.partition_point(|&x| x <= t).clamp(1, n.max(2) - 1).min(n - 1);
        if n == 1 || ts[k] == ts[k - 1] {
            return Ok(ys[k]);
        }
        let f = (t - ts[k - 1]) / (ts[k] - ts[k - 1]);
        Ok(ys[k - 1] + f * (ys[k] - ys[k - 1]))
    }
    fn map(&self, f: impl Fn(f64) -> f64) -> Series {
        Series { name: self.name.clone(), t: self.t.clone(), y: Rc::new(self.y.iter().map(|&v| f(v)).collect()) }
    }
    /// `self − o` sample by sample, named `self-o`; both on the same time grid (1e-9 relative).
    pub fn minus(&self, o: &Series) -> Res<Series> {
        if self.t.len() != o.t.len()
            || self.t.iter().zip(o.t.iter()).any(|(a, b)| (a - b).abs() > 1e-9 * a.abs().max(1.0))
        {
            return err(format!("'{}' minus '{}': the series have different time grids", self.name, o.name));
        }
        Ok(Series {
            name: format!("{}-{}", self.name, o.name),
            t: self.t.clone(),
            y: Rc::new(self.y.iter().zip(o.y.iter()).map(|(a, b)| a - b).collect()),
        })
    }
}

impl CustomType for System {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("System")
            .with_fn("add", |s: &mut System, name: &str, kind: &str| s.add(name, kind, &Map::new()))
            .with_fn("add", |s: &mut System, name: &str, kind: &str, p: Map| s.add(name, kind, &p))
            .with_fn("add_fmu", |s: &mut System, name: &str, path: &str| s.add_fmu(name, path, &Map::new()))
            .with_fn("add_fmu", |s: &mut System, name: &str, path: &str, p: Map| s.add_fmu(name, path, &p))
            .with_fn("add_fmu", |s: &mut System, name: &str, path: &str, p: Map, o: Map| {
                s.add_fmu_with(name, path, &p, &o)
            })
            .with_fn("set", |s: &mut System, path: &str, x: Dynamic| {
                let x = finite(&x, &format!("set('{path}', x): x"))?;
                s.set(path, x)
            })
            .with_fn("get", |s: &mut System, path: &str| s.get(path))
            .with_fn("connect", |s: &mut System, a: &str, b: &str| s.connect(a, b))
            .with_fn("rate", |s: &mut System, name: &str, m: Dynamic| s.rate(name, int(&m, "rate: multiple")?))
            .with_fn("coupling", |s: &mut System, mode: &str| s.set_coupling(mode))
            .with_fn("record", |s: &mut System, p: &str, a: &str| s.record(p, a))
            .with_fn("every", |s: &mut System, n: Dynamic| s.set_every(int(&n, "every(n): n")?))
            .with_fn("run", |s: &mut System, t: Dynamic| s.run(finite(&t, "run(t_end): t_end")?, None))
            .with_fn("run", |s: &mut System, t: Dynamic, name: &str| {
                s.run(finite(&t, "run(t_end, name): t_end")?, Some(name))
            })
            .with_fn("at", |s: &mut System, t: Dynamic, path: &str, x: Dynamic| {
                let t = finite(&t, &format!("at(t, '{path}', x): t"))?;
                let x = finite(&x, &format!("at(t, '{path}', x): x"))?;
                s.at(t, path, x)
            })
            .with_fn("save", |s: &mut System, name: &str| s.save(name))
            .with_fn("export_ssp", |s: &mut System, name: &str| s.export_ssp(name))
            .with_fn("to_json", |s: &mut System| s.desc.to_json())
            .with_get("h", |s: &mut System| s.desc.base_step)
            .with_get("instances", |s: &mut System| -> rhai::Array {
                s.desc.instances.iter().map(|b| b.name.clone().into()).collect()
            });
    }
}

impl CustomType for Run {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("Run")
            .with_get("name", |r: &mut Run| r.name.clone())
            .with_get("time", |r: &mut Run| to_array(&r.time))
            .with_get("aliases", |r: &mut Run| -> rhai::Array {
                r.cols.iter().map(|(a, _)| a.clone().into()).collect()
            })
            .with_get("csv", |r: &mut Run| r.csv.clone())
            .with_get("wall", |r: &mut Run| r.wall)
            .with_get("ended", |r: &mut Run| r.ended.is_some())
            .with_get("ended_by", |r: &mut Run| -> Dynamic {
                r.ended.as_ref().map_or(Dynamic::UNIT, |e| e.instance.clone().into())
            })
            .with_get("ended_at", |r: &mut Run| -> Dynamic {
                r.ended.as_ref().map_or(Dynamic::UNIT, |e| e.time.into())
            })
            .with_fn("series", |r: &mut Run, a: &str| r.series(a))
            .with_indexer_get(|r: &mut Run, a: &str| r.series(a));
    }
}

impl CustomType for Series {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("Series")
            .with_get("name", |s: &mut Series| s.name.clone())
            .with_get("time", |s: &mut Series| to_array(&s.t))
            .with_get("values", |s: &mut Series| to_array(&s.y))
            .with_fn("len", |s: &mut Series| s.y.len() as i64)
            .with_fn("first", |s: &mut Series| -> Res<f64> {
                s.nonempty("first")?;
                Ok(s.y[0])
            })
            .with_fn("last", |s: &mut Series| -> Res<f64> {
                s.nonempty("last")?;
                Ok(s.y[s.y.len() - 1])
            })
            .with_fn("min", |s: &mut Series| -> Res<f64> {
                s.nonempty("min")?;
                super::extreme(&s.name, &s.t, &s.y, "min")
            })
            .with_fn("max", |s: &mut Series| -> Res<f64> {
                s.nonempty("max")?;
                super::extreme(&s.name, &s.t, &s.y, "max")
            })
            .with_fn("at", |s: &mut Series, t: Dynamic| s.at(finite(&t, "at(t): t")?))
            .with_fn("window", |s: &mut Series, a: Dynamic, b: Dynamic| {
                s.window(finite(&a, "window(t0, t1): t0")?, finite(&b, "window(t0, t1): t1")?)
            })
            .with_fn("scale", |s: &mut Series, k: Dynamic| -> Res<Series> {
                let k = finite(&k, "scale(k): k")?;
                Ok(s.map(|v| k * v))
            })
            .with_fn("offset", |s: &mut Series, c: Dynamic| -> Res<Series> {
                let c = finite(&c, "offset(c): c")?;
                Ok(s.map(|v| v + c))
            })
            .with_fn("abs", |s: &mut Series| s.map(f64::abs))
            .with_fn("minus", |s: &mut Series, o: Series| s.minus(&o));
    }
}

/// Register `System`, `Run`, `Series`, `system`, `load_system` and `series` with `e`.
pub fn register(e: &mut Engine) {
    e.build_type::<System>().build_type::<Run>().build_type::<Series>();
    e.register_fn("system", |h: Dynamic| System::new(finite(&h, "system(h): h")?));
    e.register_fn("load_system", |path: &str| System::load(path));
    e.register_fn("series", |name: &str, t: Dynamic, y: Dynamic| {
        Series::new(name, nums(&t, "series: time")?, nums(&y, "series: values")?)
    });
}
