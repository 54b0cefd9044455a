//! [`SystemDesc`]: a whole experiment as plain data — the one description every
//! entry point (rhai scripts, `torsion simulate`, the bench function, sweeps)
//! builds a [`System`] from.
//!
//! ```text
//!   SystemDesc ──builder()──► SystemBuilder ──build(base_step, start_time)──► System
//!        │                        (every check of the master: names, kinds, parameters,
//!        │                         connections, rates, feedthrough order, unconnected inputs)
//!        └── to_json()/from_json(): the file format (module `json` below, docs/architecture.md)
//! ```
//!
//! A description holds the base step `h` (s), the start time `t0` (s), the
//! [`Coupling`], the instances (name, [`Kind`], structural arguments, parameter
//! and input start values in the order set, optional rate multiple), the
//! connections `from → to` (`instance.variable` paths), the recording (paths,
//! aliases, decimation), the scripted changes (`at t set path = value`), an
//! optional stop time and title. It is checked by replaying it into a
//! [`SystemBuilder`] ([`SystemDesc::builder`]): there is no second copy of any
//! check, and each error names the element of the description it came from
//! ([`Error::At`], a JSON path such as `connections[3]`).
//!
//! # JSON
//! `format` = [`FORMAT`], `version` = [`VERSION`]; keys in a fixed order
//! (struct fields in declaration order, structural arguments sorted by name,
//! parameters in the order they were set); numbers in shortest round-trip form
//! (`ryu`), read back exactly (`serde_json`'s `float_roundtrip`); unknown
//! fields are refused with their path; two-space indentation and a final
//! newline, so `from_json(to_json(d)) == d` and `to_json` is a fixed point.

use crate::builder::SystemBuilder;
use crate::error::Error;
use crate::manipulate::ScheduledSet;
use crate::observe::{Handle, Recorder};
use crate::system::{Coupling, RunResult, System};
use crate::view::split_path;
use serde::de::{self, MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::path::{Path, PathBuf};
use torsion_blocks::{Arg, Args};

/// The structural argument that names a file (`Table`'s CSV), resolved like an FMU path.
pub const FILE_ARG: &str = "file";
use torsion_core::Instance;

/// The `format` field of every description file.
pub const FORMAT: &str = "torsion-system";
/// The `version` this build reads and writes.
pub const VERSION: u32 = 1;

/// A whole experiment as data (module doc). Each field is the JSON key of the
/// same name; keys with a default may be left out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemDesc {
    /// `format`, required: always [`FORMAT`].
    pub format: String,
    /// `version`, required: always [`VERSION`].
    pub version: u32,
    /// `title`: a one-line title (free text); default none, not written when none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// `base_step`, required: base step `h` (s), finite and > 0.
    pub base_step: f64,
    /// `start_time`: start time `t0` (s), finite; default 0.
    #[serde(default)]
    pub start_time: f64,
    /// `stop_time`: stop time (s) for `torsion simulate` when `--t-end` is not given;
    /// default none, not written when none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_time: Option<f64>,
    /// `coupling`: `"gauss_seidel"` (default) or `"jacobi"`.
    #[serde(default)]
    pub coupling: Coupling,
    /// `instances`, required: instances in insertion order (names unique).
    pub instances: Vec<InstanceDesc>,
    /// `connections`: connections from an output to an input; default none.
    #[serde(default)]
    pub connections: Vec<Connection>,
    /// `recording`: what a run records; default nothing, every base step.
    #[serde(default)]
    pub recording: Recording,
    /// `changes`: scripted changes, applied by a [`ScheduledSet`]; default none,
    /// not written when none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub changes: Vec<Change>,
    /// Folder that relative paths in the description (FMU files, Table files) resolve
    /// against: the description file's folder when read from a file. Not
    /// part of the file.
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

/// What an instance is made from.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// A kind of torsion's block registry (`torsion blocks` lists them).
    Block(String),
    /// An FMU file, its path relative to the description's folder
    /// (JSON: `"kind": "fmu", "path": "plant.fmu"`).
    Fmu(String),
}

impl Kind {
    /// The JSON `kind` string: the registry kind or `"fmu"`.
    pub fn name(&self) -> &str {
        match self {
            Kind::Block(k) => k,
            Kind::Fmu(_) => "fmu",
        }
    }
}

/// One instance of a description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawInstance", into = "RawInstance")]
pub struct InstanceDesc {
    /// `name`, required: the instance name in paths (non-empty, no `.`, no whitespace).
    pub name: String,
    /// `kind`, required: a registry kind, or `"fmu"` with the file in `path`.
    pub kind: Kind,
    /// `args`: structural (construction-time) arguments, sorted by name; default none.
    pub args: Args,
    /// `params`: parameter and input start values by variable name, in the order set;
    /// default none (the block's start values).
    pub params: Params,
    /// `rate`: step multiple `m` (`h_i = m·h`), ≥ 1; default 1, or derived from the
    /// sample time of a sampled block.
    pub rate: Option<u32>,
    /// `isolate` (kind `fmu` only): run the FMU in a host process, one for the isolated
    /// FMUs of the system (`torsion_fmu::isolate`: a crash or a hang is an error of this
    /// instance, and ends the other isolated FMUs of the system with it);
    /// default false, not written when false. [`set_isolate_all_fmus`] isolates every FMU.
    pub isolate: bool,
    /// `call_timeout` (kind `fmu` only): when isolated, the longest one call into the
    /// FMU may take (s), in (0, 86400]; default `torsion_fmu::isolate::DEFAULT_CALL_TIMEOUT`.
    pub call_timeout: Option<f64>,
    /// `strict`: the instance ending the simulation (an FMU's `terminateSimulation`, FMI 2
    /// `Discard` with `fmi2Terminated`) is an error of the run, as any failed step; default
    /// false (the run ends there cleanly: [`crate::RunResult::ended`]), not written when false.
    pub strict: bool,
    /// `interface` (kind `fmu` only): `"co-simulation"` (the default when the FMU has it) or
    /// `"model-exchange"`, with the solver options `solver`, `rtol`, `atol`, `max_step`
    /// ([`torsion_fmu::me::Interface::parse`]); not written when default.
    pub interface: torsion_fmu::me::Interface,
}

/// The interface options of kind `fmu` (re-exported for the script layer).
pub use torsion_fmu::me::{Interface as FmuInterface, InterfaceText as FmuInterfaceText};

static ISOLATE_ALL: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Isolate every FMU instance made by [`SystemDesc::instantiate`] in this process from now
/// on, as if each had `isolate: true` (`torsion run --isolate-fmus`, `torsion simulate --isolate-fmus`).
pub fn set_isolate_all_fmus(on: bool) {
    ISOLATE_ALL.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// Whether [`set_isolate_all_fmus`] is on.
pub fn isolate_all_fmus() -> bool {
    ISOLATE_ALL.load(std::sync::atomic::Ordering::Relaxed)
}

/// Largest `call_timeout` (s): one day.
pub const MAX_CALL_TIMEOUT: f64 = 86_400.0;

impl InstanceDesc {
    /// An instance of registry kind `kind` without arguments or parameters.
    pub fn block(name: &str, kind: &str) -> Self {
        InstanceDesc {
            name: name.to_string(),
            kind: Kind::Block(kind.to_string()),
            args: Args::new(),
            params: Params::default(),
            rate: None,
            isolate: false,
            call_timeout: None,
            strict: false,
            interface: Default::default(),
        }
    }
    /// Builder-style: set parameters in order.
    pub fn with(mut self, params: &[(&str, f64)]) -> Self {
        for (n, x) in params {
            self.params.set(n, *x);
        }
        self
    }
}

/// The JSON shape of an instance (see [`InstanceDesc`]).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInstance {
    name: String,
    kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    path: Option<String>,
    #[serde(default, skip_serializing_if = "Args::is_empty")]
    args: Args,
    #[serde(default, skip_serializing_if = "Params::is_empty")]
    params: Params,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rate: Option<u32>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    isolate: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    call_timeout: Option<f64>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    strict: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    interface: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    solver: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rtol: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    atol: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_step: Option<f64>,
}

impl TryFrom<RawInstance> for InstanceDesc {
    type Error = String;
    fn try_from(r: RawInstance) -> Result<Self, String> {
        let kind = match (r.kind.as_str(), r.path) {
            ("fmu", Some(p)) => Kind::Fmu(p),
            ("fmu", None) => {
                return Err(format!("instance '{}': kind \"fmu\" needs a \"path\" to the FMU file", r.name))
            }
            (k, None) => Kind::Block(k.to_string()),
            (k, Some(_)) => {
                return Err(format!("instance '{}': \"path\" is only for kind \"fmu\", not for kind \"{k}\"", r.name))
            }
        };
        if !matches!(kind, Kind::Fmu(_)) && (r.isolate || r.call_timeout.is_some()) {
            return Err(format!(
                "instance '{}': \"isolate\" and \"call_timeout\" are only for kind \"fmu\", not for kind \"{}\"",
                r.name,
                kind.name()
            ));
        }
        if let Some(s) = r.call_timeout.filter(|s| !(s.is_finite() && *s > 0.0 && *s <= MAX_CALL_TIMEOUT)) {
            return Err(format!("instance '{}': call_timeout = {s} s is outside (0, {MAX_CALL_TIMEOUT}] s", r.name));
        }
        let text = torsion_fmu::me::InterfaceText {
            interface: r.interface,
            solver: r.solver,
            rtol: r.rtol,
            atol: r.atol,
            max_step: r.max_step,
        };
        if !matches!(kind, Kind::Fmu(_)) && text != Default::default() {
            return Err(format!(
                "instance '{}': \"interface\", \"solver\", \"rtol\", \"atol\" and \"max_step\" are only for kind \"fmu\", not for kind \"{}\"",
                r.name,
                kind.name()
            ));
        }
        let interface = torsion_fmu::me::Interface::parse(&text).map_err(|e| format!("instance '{}': {e}", r.name))?;
        Ok(InstanceDesc {
            name: r.name,
            kind,
            args: r.args,
            params: r.params,
            rate: r.rate,
            isolate: r.isolate,
            call_timeout: r.call_timeout,
            strict: r.strict,
            interface,
        })
    }
}

impl From<InstanceDesc> for RawInstance {
    fn from(d: InstanceDesc) -> Self {
        let (kind, path) = match d.kind {
            Kind::Block(k) => (k, None),
            Kind::Fmu(p) => ("fmu".to_string(), Some(p)),
        };
        let t = d.interface.text();
        RawInstance {
            name: d.name,
            kind,
            path,
            args: d.args,
            params: d.params,
            rate: d.rate,
            isolate: d.isolate,
            call_timeout: d.call_timeout,
            strict: d.strict,
            interface: t.interface,
            solver: t.solver,
            rtol: t.rtol,
            atol: t.atol,
            max_step: t.max_step,
        }
    }
}

/// Values by variable name in the order they were set (a JSON object in that order;
/// a name given twice in a file is an error). Names are indexed: `get` and `set` take constant
/// time, so a description or SSP that sets every variable of a large FMU is read in linear time.
#[derive(Debug, Clone, Default)]
pub struct Params {
    list: Vec<(String, f64)>,
    at: std::collections::HashMap<String, usize>,
}

impl PartialEq for Params {
    fn eq(&self, o: &Self) -> bool {
        self.list == o.list
    }
}

impl Params {
    /// The value set for `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.at.get(name).map(|&i| self.list[i].1)
    }
    /// Set `name` (in place when already set, else appended).
    pub fn set(&mut self, name: &str, x: f64) {
        match self.at.get(name) {
            Some(&i) => self.list[i].1 = x,
            None => {
                self.at.insert(name.to_string(), self.list.len());
                self.list.push((name.to_string(), x));
            }
        }
    }
    /// No value set.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }
    /// How many values are set.
    pub fn len(&self) -> usize {
        self.list.len()
    }
    /// `(name, value)` pairs in order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, f64)> + '_ {
        self.list.iter().map(|(n, x)| (n.as_str(), *x))
    }
    /// `(name, value)` pairs in order.
    pub fn pairs(&self) -> Vec<(&str, f64)> {
        self.iter().collect()
    }
}

impl Serialize for Params {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.list.len()))?;
        for (n, x) in &self.list {
            m.serialize_entry(n, x)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for Params {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Params;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object of variable names and numbers")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Params, A::Error> {
                let mut p = Params::default();
                while let Some(k) = a.next_key::<String>()? {
                    if p.at.contains_key(&k) {
                        return Err(de::Error::custom(format!("'{k}' is given twice")));
                    }
                    let x = a.next_value::<ExactNum>()?.0;
                    p.set(&k, x);
                }
                Ok(p)
            }
        }
        d.deserialize_map(V)
    }
}

/// A JSON number as `f64`; an integer that `f64` cannot hold exactly (beyond ±2^53, e.g. an Int64
/// parameter of 2^53 + 1) is refused, never rounded.
struct ExactNum(f64);

impl<'de> Deserialize<'de> for ExactNum {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        fn int<E: de::Error>(i: i128) -> Result<ExactNum, E> {
            if (i as f64) as i128 == i {
                Ok(ExactNum(i as f64))
            } else {
                Err(E::custom(format!(
                    "{i} cannot be given exactly: values travel as f64, which holds every integer in \
                     [-9007199254740992, 9007199254740992] (±2^53) but not this one (it would become {})",
                    (i as f64) as i128
                )))
            }
        }
        impl<'de> Visitor<'de> for V {
            type Value = ExactNum;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("f64")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<ExactNum, E> {
                Ok(ExactNum(x))
            }
            fn visit_i64<E: de::Error>(self, i: i64) -> Result<ExactNum, E> {
                int(i.into())
            }
            fn visit_u64<E: de::Error>(self, u: u64) -> Result<ExactNum, E> {
                int(u.into())
            }
        }
        d.deserialize_any(V)
    }
}

/// A connection from output `from` to input `to` (`instance.variable`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Connection {
    /// `from`: `instance.variable` path of the output.
    pub from: String,
    /// `to`: `instance.variable` path of the input.
    pub to: String,
}

/// What a run records: every `every`-th base step (first and last always), the variables in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Recording {
    /// `every`: decimation, ≥ 1 (base steps between rows); default 1.
    #[serde(default = "one")]
    pub every: u64,
    /// `vars`: the recorded variables, in column order; default none.
    #[serde(default)]
    pub vars: Vec<Record>,
}

fn one() -> u64 {
    1
}

impl Default for Recording {
    fn default() -> Self {
        Recording { every: 1, vars: Vec::new() }
    }
}

/// One recorded variable: `path` (`instance.variable`) as column `alias`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Record {
    /// `path`: `instance.variable` of any variable.
    pub path: String,
    /// `alias`: column name; unique, non-empty, not `time`, without quotes or line breaks.
    pub alias: String,
}

/// A scripted change: at time `t` (s, on the grid) set `path` to `value`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Change {
    /// `t`: time of the change (s), on the grid `t0 + k·h`.
    pub t: f64,
    /// `path`: `instance.variable` of a parameter or an unconnected input.
    pub path: String,
    /// `value`: the value set.
    pub value: f64,
}

/// A finished run of a description: its recorder and the master's run result.
pub struct Simulation {
    /// The recorder of [`SystemDesc::recording`], holding the rows of the run.
    pub recorder: Recorder,
    /// Steps, final time and wall time of the run.
    pub result: RunResult,
    /// [`System::warnings`] of the built system.
    pub warnings: Vec<String>,
}

fn at(at: String) -> impl FnOnce(Error) -> Error {
    move |e| Error::At { at, source: Box::new(e) }
}

impl SystemDesc {
    /// An empty description with base step `h` (s), start time 0, Gauss–Seidel coupling.
    pub fn new(base_step: f64) -> Self {
        SystemDesc {
            format: FORMAT.to_string(),
            version: VERSION,
            title: None,
            base_step,
            start_time: 0.0,
            stop_time: None,
            coupling: Coupling::GaussSeidel,
            instances: Vec::new(),
            connections: Vec::new(),
            recording: Recording::default(),
            changes: Vec::new(),
            base_dir: None,
        }
    }

    /// Index of the instance named `name`.
    pub fn index(&self, name: &str) -> Result<usize, Error> {
        self.instances.iter().position(|i| i.name == name).ok_or_else(|| Error::UnknownInstance {
            name: name.to_string(),
            known: if self.instances.is_empty() {
                "(none)".to_string()
            } else {
                self.instances.iter().map(|i| i.name.as_str()).collect::<Vec<_>>().join(", ")
            },
        })
    }

    /// A fresh [`Instance`] of instance `i` with its parameters set (an isolated FMU in a
    /// host of its own).
    pub fn instantiate(&self, i: usize) -> Result<Instance, Error> {
        self.instantiate_in(i, &torsion_fmu::isolate::Group::new(&Default::default()))
    }

    /// [`SystemDesc::instantiate`] with an isolated FMU in the host of `hosts` (the
    /// isolated FMUs of one system share one host: [`SystemDesc::builder_in`]).
    pub fn instantiate_in(&self, i: usize, hosts: &torsion_fmu::isolate::Group) -> Result<Instance, Error> {
        let d = &self.instances[i];
        match &d.kind {
            Kind::Block(kind) => {
                let args = match d.args.get(FILE_ARG) {
                    Some(Arg::Text(p)) => {
                        let mut a = d.args.clone();
                        a.insert(FILE_ARG.into(), Arg::Text(self.resolve_file(p).to_string_lossy().into_owned()));
                        std::borrow::Cow::Owned(a)
                    }
                    _ => std::borrow::Cow::Borrowed(&d.args),
                };
                Ok(torsion_blocks::instantiate(&d.name, kind, &args, &d.params.pairs())?)
            }
            Kind::Fmu(path) => {
                let full = self.resolve_file(path);
                let fmu_err = |e| Error::Fmu(Box::new(e));
                let mut inst = if d.isolate || isolate_all_fmus() {
                    let timeout = d
                        .call_timeout
                        .map_or(torsion_fmu::isolate::DEFAULT_CALL_TIMEOUT, std::time::Duration::from_secs_f64);
                    hosts.instantiate_as(&full, &d.name, &Default::default(), &d.interface, timeout).map_err(fmu_err)?
                } else {
                    torsion_fmu::me::instantiate(&full, &d.name, &d.interface).map_err(fmu_err)?
                };
                for (n, x) in d.params.iter() {
                    inst.set(n, x)?;
                }
                Ok(inst)
            }
        }
    }

    /// The opened FMUs of the FMU instances that run in this process ([`torsion_fmu::me::open`],
    /// the files [`SystemDesc::instantiate`] makes them from; isolated ones load in their host):
    /// kept by a caller, they stay unpacked and loaded for every later build of the description.
    /// A file that does not open is left out (its build reports why).
    pub fn open_fmus(&self) -> Vec<std::sync::Arc<torsion_fmu::Fmu>> {
        let isolate_all = isolate_all_fmus();
        let me = |d: &InstanceDesc| matches!(d.interface, torsion_fmu::me::Interface::ModelExchange(_));
        self.instances
            .iter()
            .filter(|d| me(d) || !(d.isolate || isolate_all))
            .filter_map(|d| match &d.kind {
                Kind::Fmu(p) => torsion_fmu::me::open(&self.resolve_file(p), &d.interface).ok(),
                Kind::Block(_) => None,
            })
            .collect()
    }

    /// [`SystemDesc::instantiate`] for checking only (and for reading start values): an FMU
    /// instance is made from the model description alone ([`torsion_fmu::check::instance`]:
    /// it has the variables and start values, but cannot run), a block instance as there.
    pub fn check_instance(&self, i: usize) -> Result<Instance, Error> {
        let d = &self.instances[i];
        let Kind::Fmu(path) = &d.kind else { return self.instantiate(i) };
        let full = self.resolve_file(path);
        let mut inst =
            torsion_fmu::check::instance(full, &d.name, &d.interface).map_err(|e| Error::Fmu(Box::new(e)))?;
        for (n, x) in d.params.iter() {
            inst.set(n, x)?;
        }
        Ok(inst)
    }

    /// The one resolver of the files a description references (an FMU instance's `path`, a
    /// `Table`'s `file`, [`SystemDesc::file_refs`]): `path` as given if absolute, else
    /// relative to [`SystemDesc::base_dir`] (the working directory when there is none).
    pub fn resolve_file(&self, path: &str) -> PathBuf {
        match &self.base_dir {
            Some(b) => b.join(path),
            None => PathBuf::from(path),
        }
    }

    /// The file of an FMU instance ([`SystemDesc::resolve_file`]).
    pub fn fmu_path(&self, path: &str) -> PathBuf {
        self.resolve_file(path)
    }

    /// Every file the description references, as `(JSON path of the element, path as
    /// written)`: FMU instances' `path` and the `file` structural argument (`Table`).
    pub fn file_refs(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for (i, d) in self.instances.iter().enumerate() {
            if let Kind::Fmu(p) = &d.kind {
                out.push((format!("instances[{i}].path"), p.clone()));
            }
            if let Some(Arg::Text(p)) = d.args.get(FILE_ARG) {
                out.push((format!("instances[{i}].args.{FILE_ARG}"), p.clone()));
            }
        }
        out
    }

    /// Replace every file reference ([`SystemDesc::file_refs`]) by `f(JSON path, resolved
    /// path)` (e.g. a sandbox's checked absolute path); the first error stops it.
    pub fn map_file_refs<E>(&mut self, mut f: impl FnMut(&str, &Path) -> Result<PathBuf, E>) -> Result<(), E> {
        let base = self.clone();
        for (i, d) in self.instances.iter_mut().enumerate() {
            if let Kind::Fmu(p) = &mut d.kind {
                *p = f(&format!("instances[{i}].path"), &base.resolve_file(p))?.to_string_lossy().into_owned();
            }
            if let Some(Arg::Text(p)) = d.args.get_mut(FILE_ARG) {
                *p = f(&format!("instances[{i}].args.{FILE_ARG}"), &base.resolve_file(p))?
                    .to_string_lossy()
                    .into_owned();
            }
        }
        Ok(())
    }

    /// The description with its FMU paths rewritten relative to `dir` (where it is
    /// about to be saved), and `base_dir = dir`. Paths that cannot be made relative
    /// (another drive, a file that does not exist) are kept absolute.
    pub fn relocated(&self, dir: &Path) -> SystemDesc {
        let mut d = self.clone();
        let to = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
        let rel = |p: &str| {
            let abs = self.resolve_file(p);
            let abs = abs.canonicalize().unwrap_or(abs);
            relative(&abs, &to).unwrap_or(abs).to_string_lossy().into_owned()
        };
        for inst in &mut d.instances {
            if let Kind::Fmu(p) = &mut inst.kind {
                *p = rel(p);
            }
            if let Some(Arg::Text(p)) = inst.args.get_mut(FILE_ARG) {
                *p = rel(p);
            }
        }
        d.base_dir = Some(dir.to_path_buf());
        d
    }

    /// Set parameter (or input start value) `path` = `instance.variable` to `x` on the
    /// instance's parameters (in place when already set). Only the instance is checked
    /// here; [`SystemDesc::builder`] checks the variable and the value.
    pub fn set_param(&mut self, path: &str, x: f64) -> Result<(), Error> {
        let (i, v) = split_path(path)?;
        let i = self.index(i)?;
        self.instances[i].params.set(v, x);
        Ok(())
    }

    /// The value of parameter `path` in the description: as set, else the block's start value.
    pub fn param_value(&self, path: &str) -> Result<f64, Error> {
        let (i, v) = split_path(path)?;
        let i = self.index(i)?;
        if let Some(x) = self.instances[i].params.get(v) {
            return Ok(x);
        }
        // An FMU variable of a type the importer cannot exchange says why ([`Error::Unusable`]).
        let mut inst = self.check_instance(i).map_err(|e| self.explain(e))?;
        inst.get(v).map_err(|e| self.explain(Error::Instance(e)))
    }

    /// Replay the description into a [`SystemBuilder`]: instances (with their
    /// parameters), connections, rates, coupling and the scripted changes —
    /// every check of the builder, each error wrapped in [`Error::At`] with the
    /// JSON path of the element. The recording is checked here too (paths and
    /// aliases) but not attached: see [`SystemDesc::recorder`].
    pub fn builder(&self) -> Result<SystemBuilder, Error> {
        self.builder_in(&torsion_fmu::isolate::Group::new(&Default::default()))
    }

    /// [`SystemDesc::builder`] with the isolated FMUs in the host of `hosts` (one host per
    /// system; a caller that keeps `hosts` keeps the host and its loaded FMUs between builds).
    pub fn builder_in(&self, hosts: &torsion_fmu::isolate::Group) -> Result<SystemBuilder, Error> {
        self.replay(Some(hosts)).map_err(|e| self.explain(e))
    }

    /// The checks of [`SystemDesc::builder`] (every one: instances, parameters and their
    /// ranges, connections, rates, recording, changes) without instantiating an FMU: an FMU
    /// instance is checked against its model description ([`torsion_fmu::check::instance`],
    /// read once per file, nothing unpacked or loaded). For a description edited step by
    /// step (a script's `System`); [`SystemDesc::check`] also builds and initializes.
    pub fn check_edit(&self) -> Result<(), Error> {
        self.replay(None).map(drop).map_err(|e| self.explain(e))
    }

    /// An unknown variable of an FMU instance that the FMU has but cannot exchange (a String,
    /// Binary or Clock variable, an array) becomes [`Error::Unusable`] with the reason.
    #[cold]
    fn explain(&self, e: Error) -> Error {
        let why = |instance: &str, name: &str| {
            let d = self.instances.iter().find(|d| d.name == instance)?;
            let Kind::Fmu(p) = &d.kind else { return None };
            let (causality, why) = torsion_fmu::Fmu::why_unusable_in(&self.resolve_file(p), name)?;
            Some(format!("{why} (causality {causality})"))
        };
        match e {
            Error::At { at, source } => Error::At { at, source: Box::new(self.explain(*source)) },
            Error::UnknownVariable { instance, kind, name, known } => match why(&instance, &name) {
                Some(why) => Error::Unusable { instance, kind, name, why },
                None => Error::UnknownVariable { instance, kind, name, known },
            },
            Error::Instance(torsion_core::Error::UnknownVariable { instance, kind, name, known }) => {
                match why(&instance, &name) {
                    Some(why) => Error::Unusable { instance, kind, name, why },
                    None => Error::Instance(torsion_core::Error::UnknownVariable { instance, kind, name, known }),
                }
            }
            e => e,
        }
    }

    /// The replay of [`SystemDesc::builder_in`] (errors not yet explained); without `hosts`,
    /// for checking only.
    fn replay(&self, hosts: Option<&torsion_fmu::isolate::Group>) -> Result<SystemBuilder, Error> {
        if self.format != FORMAT {
            return Err(Error::DescFormat { found: self.format.clone() });
        }
        if self.version != VERSION {
            return Err(Error::DescVersion { found: self.version, supported: VERSION });
        }
        let mut b = SystemBuilder::new();
        b.coupling(self.coupling);
        // names and aliases looked up by hash: building stays linear in the description's size
        let mut index: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
        for (i, d) in self.instances.iter().enumerate() {
            index.entry(d.name.as_str()).or_insert(i);
        }
        for i in 0..self.instances.len() {
            let inst = match hosts {
                Some(h) => self.instantiate_in(i, h),
                None => self.check_instance(i),
            };
            let inst = inst.map_err(at(format!("instances[{i}]")))?;
            b.add(inst).map_err(at(format!("instances[{i}]")))?;
        }
        for (j, c) in self.connections.iter().enumerate() {
            b.connect(&c.from, &c.to).map_err(at(format!("connections[{j}]")))?;
            let (di, dv) = split_path(&c.to)?;
            let i = match index.get(di) {
                Some(&i) => i,
                None => self.index(di)?,
            };
            if self.instances[i].params.get(dv).is_some() {
                return Err(Error::ConnectedInput { input: c.to.clone(), from: c.from.clone() })
                    .map_err(at(format!("instances[{i}].params.{dv}")));
            }
        }
        for (i, d) in self.instances.iter().enumerate() {
            if let Some(m) = d.rate {
                b.rate(&d.name, m).map_err(at(format!("instances[{i}].rate")))?;
            }
            if d.strict {
                b.strict(&d.name, true).map_err(at(format!("instances[{i}].strict")))?;
            }
        }
        let mut aliases = std::collections::HashSet::with_capacity(self.recording.vars.len());
        for (j, r) in self.recording.vars.iter().enumerate() {
            let (i, v) = split_path(&r.path).map_err(at(format!("recording.vars[{j}].path")))?;
            b.resolve(i, v).map_err(at(format!("recording.vars[{j}].path")))?;
            let earlier = aliases.contains(r.alias.as_str()).then_some(r.alias.as_str());
            crate::observe::check_alias(&r.alias, earlier.into_iter())
                .map_err(at(format!("recording.vars[{j}].alias")))?;
            aliases.insert(r.alias.as_str());
        }
        if self.recording.every == 0 {
            return Err(Error::Recorder { what: "decimation 'every' must be >= 1, got 0".into() })
                .map_err(at("recording.every".into()));
        }
        for (j, c) in self.changes.iter().enumerate() {
            let (i, v) = split_path(&c.path).map_err(at(format!("changes[{j}].path")))?;
            b.resolve(i, v).map_err(at(format!("changes[{j}].path")))?;
        }
        if !self.changes.is_empty() {
            let s = self.changes.iter().fold(ScheduledSet::new(), |s, c| s.at(c.t, &c.path, c.value));
            b.manipulate(s);
        }
        Ok(b)
    }

    /// The recorder of [`SystemDesc::recording`], with room for `rows` rows.
    pub fn recorder(&self, rows: usize) -> Recorder {
        let r = Recorder::new().every(self.recording.every).reserve(rows);
        self.recording.vars.iter().fold(r, |r, v| r.record(&v.path, &v.alias))
    }

    /// [`SystemDesc::builder`] then `build(base_step, start_time)`.
    pub fn build(&self) -> Result<System, Error> {
        self.builder()?.build(self.base_step, self.start_time)
    }

    /// Every check, including those of `build` (unconnected inputs, rates,
    /// algebraic loops, initialization) and the recorder's.
    pub fn check(&self) -> Result<(), Error> {
        let mut b = self.builder()?;
        b.observe(self.recorder(0));
        b.build(self.base_step, self.start_time).map(drop)
    }

    /// Number of base steps from the start time to `t_end`: `t_end` must lie on the
    /// grid `t0 + k·h` (within 1e-9 relative) with `k ≥ 1`.
    pub fn steps_to(&self, t_end: f64) -> Result<u64, Error> {
        let k = crate::state::grid_step(t_end, self.start_time, self.base_step, "end time")?;
        if k == 0 {
            return Err(Error::InThePast { what: "end time", t: t_end, now: self.start_time });
        }
        Ok(k)
    }

    /// Build, record [`SystemDesc::recording`], run to `t_end`, terminate.
    /// `extra` may add observers (e.g. a progress bar) before the build.
    pub fn simulate(&self, t_end: f64, extra: impl FnOnce(&mut SystemBuilder)) -> Result<Simulation, Error> {
        let steps = self.steps_to(t_end)?;
        if self.recording.vars.is_empty() {
            return Err(Error::Recorder { what: "nothing is recorded: the recording has no variables".into() });
        }
        let rows = (steps / self.recording.every.max(1)) as usize + 2;
        let mut b = self.builder()?;
        let h: Handle<Recorder> = b.observe(self.recorder(rows));
        extra(&mut b);
        let mut sys = b.build(self.base_step, self.start_time)?;
        let warnings = sys.warnings();
        let result = sys.run_until(t_end)?;
        sys.terminate()?;
        let recorder = sys.take_observer(h).ok_or_else(|| Error::Other("the recorder was lost".into()))?;
        Ok(Simulation { recorder, result, warnings })
    }

    /// The description as JSON (module doc: key order, numbers, final newline).
    pub fn to_json(&self) -> String {
        let mut buf = Vec::new();
        let fmt = serde_json::ser::PrettyFormatter::with_indent(b"  ");
        let mut ser = serde_json::Serializer::with_formatter(&mut buf, fmt);
        self.serialize(&mut ser).expect("a SystemDesc always serializes");
        let mut s = String::from_utf8(buf).expect("serde_json writes UTF-8");
        s.push('\n');
        s
    }

    /// Read a description from JSON text; `file` names it in errors. Checks the
    /// shape (types, unknown fields, `format`, `version`, finite numbers), not the
    /// system: call [`SystemDesc::check`] for that.
    pub fn from_json(text: &str, file: &str) -> Result<Self, Error> {
        let mut de = serde_json::Deserializer::from_str(text);
        let d: SystemDesc = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            Error::Json {
                file: file.to_string(),
                line: inner.line(),
                column: inner.column(),
                path,
                msg: json_msg(&inner),
            }
        })?;
        de.end().map_err(|e| Error::Json {
            file: file.to_string(),
            line: e.line(),
            column: e.column(),
            path: ".".into(),
            msg: json_msg(&e),
        })?;
        if d.format != FORMAT {
            return Err(Error::DescFormat { found: d.format });
        }
        if d.version != VERSION {
            return Err(Error::DescVersion { found: d.version, supported: VERSION });
        }
        Ok(d)
    }

    /// Read and check a description file; relative paths in it resolve against its folder.
    pub fn load(path: &Path) -> Result<Self, Error> {
        let target = path.display().to_string();
        let text = torsion_core::output::read_text_bounded(path, torsion_core::output::MAX_READ_BYTES)
            .map_err(|source| Error::Io { target: target.clone(), source })?;
        let mut d = Self::from_json(&text, &target)?;
        d.base_dir = Some(path.parent().map(Path::to_path_buf).unwrap_or_default());
        d.check().map_err(|e| Error::In { file: target, source: Box::new(e) })?;
        Ok(d)
    }

    /// [`SystemDesc::load`] with every file the description references replaced by
    /// `resolve(JSON path, resolved path)` ([`SystemDesc::map_file_refs`]) *before* it is
    /// checked — the check opens the FMUs (and loads their binaries) and the Table files, so
    /// a sandbox must see them first.
    pub fn load_with(path: &Path, resolve: impl FnMut(&str, &Path) -> Result<PathBuf, String>) -> Result<Self, Error> {
        let target = path.display().to_string();
        let text = torsion_core::output::read_text_bounded(path, torsion_core::output::MAX_READ_BYTES)
            .map_err(|source| Error::Io { target: target.clone(), source })?;
        let mut d = Self::from_json(&text, &target)?;
        d.base_dir = Some(path.parent().map(Path::to_path_buf).unwrap_or_default());
        d.map_file_refs(resolve).map_err(|e| Error::In { file: target.clone(), source: Box::new(Error::Other(e)) })?;
        d.check().map_err(|e| Error::In { file: target, source: Box::new(e) })?;
        Ok(d)
    }

    /// Write [`SystemDesc::to_json`] to `path` (a new file, or one its folder's manifest lists:
    /// [`torsion_core::output`]).
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        use torsion_core::output::{write_bytes, Replace};
        write_bytes(path, Replace::Listed, self.to_json().as_bytes())?;
        Ok(())
    }
}

/// `path` relative to the folder `from` (both absolute), with `..` where needed.
fn relative(path: &Path, from: &Path) -> Option<PathBuf> {
    if !(path.is_absolute() && from.is_absolute()) {
        return None;
    }
    let (a, b): (Vec<_>, Vec<_>) = (path.components().collect(), from.components().collect());
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return None;
    }
    let mut r = PathBuf::new();
    for _ in common..b.len() {
        r.push("..");
    }
    for c in &a[common..] {
        r.push(c);
    }
    Some(r)
}

/// serde_json's message without its trailing " at line L column C" (the error names them).
fn json_msg(e: &serde_json::Error) -> String {
    let s = e.to_string();
    match s.rfind(" at line ") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}
