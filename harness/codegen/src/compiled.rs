//! `torsion simulate FILE.json --compiled`: a description run by its generated code.
//!
//! The description is lowered ([`crate::lower`]) and its crate generated with every parameter
//! and start value set to 0 — the *structure*: kinds, connections, what is read, the
//! controllers' state counts and anti-windup schemes, the encoders' timing. The structure's
//! text with torsion's version gives the cache key; the crate is built once per key with cargo
//! (`--features std`: the simulation's math, `--crate-type cdylib`) into the cache folder
//! ([`Cache`]), then loaded. A run passes the description's own parameters and state as the
//! `torsion_sys_state` words (same order as the generated structs, checked against the library's
//! `torsion_sys_words`), steps it and hands each recorded row to a [`Recorder`] of the
//! description — the same rows, times and CSV writer as the interpreted master. So one build
//! serves every run of a Monte Carlo study over parameter values.
//!
//! Values are checked finite as they are recorded (an error names the column and the time);
//! the interpreted master, which checks every value leaving an instance, gives the fuller error.
#![allow(unsafe_code)]

use crate::emit::{self, TORSION_VERSION};
use crate::error::CodegenError;
use crate::lower::{lower, Lowered};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex, OnceLock};
use torsion_master::{Recorder, SystemDesc};

/// Name of the generated crate of a compiled run (`torsion_sys`).
pub const NAME: &str = "sys";

/// The folder of the built libraries: `$TORSION_CACHE_DIR`, else `$XDG_CACHE_HOME/torsion/compiled`,
/// else `$HOME/.cache/torsion/compiled`; one folder per cache key and a shared cargo target folder.
#[derive(Debug, Clone)]
pub struct Cache {
    /// The cache folder.
    pub dir: PathBuf,
}

impl Cache {
    /// The cache folder of this user (doc of [`Cache`]).
    pub fn default_dir() -> Result<Self, CodegenError> {
        let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
        let dir = var("TORSION_CACHE_DIR")
            .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("torsion/compiled")))
            .or_else(|| var("HOME").map(|d| d.join(".cache/torsion/compiled")))
            .ok_or_else(|| CodegenError::Unsupported {
                what: "--compiled".into(),
                why: "no cache folder: set TORSION_CACHE_DIR (or HOME)".into(),
            })?;
        Ok(Cache { dir })
    }
    /// A cache in `dir`.
    pub fn at(dir: impl Into<PathBuf>) -> Self {
        Cache { dir: dir.into() }
    }
}

/// A built and loaded compiled system.
#[derive(Clone)]
pub struct Compiled {
    lib: Arc<libloading::Library>,
    words: [u64; 4],
    /// The cache key (hex).
    pub key: String,
    /// Whether the library came from the cache (no build).
    pub cached: bool,
    /// The library file.
    pub path: PathBuf,
}

/// FNV-1a, 64 bit: a cache key stable across builds and platforms.
fn fnv(parts: &[&str]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.bytes().chain([0xff]) {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// `l` with every value 0: the structure only.
fn structure(l: &Lowered) -> Lowered {
    let mut s = l.clone();
    s.h = 0.0;
    s.t0 = 0.0;
    for u in &mut s.units {
        for f in u.params.iter_mut().chain(u.vars.iter_mut()) {
            f.values.iter_mut().for_each(|x| *x = 0.0);
        }
    }
    s.ins.iter_mut().for_each(|p| p.start = 0.0);
    s.origin = "a system structure (torsion simulate --compiled)".into();
    s
}

fn lib_file() -> String {
    format!("{}torsion_{NAME}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX)
}

/// Build (or find in `cache`) and load the generated code of `l`'s structure.
pub fn load(l: &Lowered, cache: &Cache) -> Result<Compiled, CodegenError> {
    let s = structure(l);
    let lib_rs = emit::lib_rs(&s, NAME);
    let toml = emit::cargo_toml(NAME, &s.origin);
    static KERNELS: OnceLock<String> = OnceLock::new();
    let kernels = KERNELS.get_or_init(|| {
        let parts: Vec<&str> = emit::KERNEL_SOURCES.iter().flat_map(|(n, t)| [*n, *t]).collect();
        format!("{:016x}", fnv(&parts))
    });
    let flags = host_flags();
    let key = format!("{:016x}", fnv(&[TORSION_VERSION, lib_rs.as_str(), toml.as_str(), kernels, &flags.join(" ")]));
    let dir = cache.dir.join(&key);
    let path = dir.join(lib_file());
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| CodegenError::Io { path: p, source }
    };
    let cached = path.is_file();
    if !cached {
        let src = dir.join("crate");
        let g = crate::Generated {
            name: NAME.into(),
            lowered: s.clone(),
            files: {
                let mut f = vec![
                    (PathBuf::from("Cargo.toml"), toml.clone()),
                    (PathBuf::from("src/lib.rs"), lib_rs.clone()),
                    (PathBuf::from("torsion-kernels/Cargo.toml"), emit::kernels_toml()),
                ];
                f.extend(
                    emit::KERNEL_SOURCES
                        .iter()
                        .map(|(n, t)| (PathBuf::from("torsion-kernels/src").join(n), t.to_string())),
                );
                f
            },
        };
        g.write(&src)?;
        let target = cache.dir.join("target");
        let built = cargo_cdylib(&src, &target, &flags)?;
        let tmp = dir.join(format!("{}.{}.tmp", lib_file(), std::process::id()));
        std::fs::copy(&built, &tmp).map_err(io(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(io(&path))?;
    }
    // a library stays loaded for the rest of the process: the runs of a study load it once
    static LOADED: OnceLock<Mutex<HashMap<PathBuf, Arc<libloading::Library>>>> = OnceLock::new();
    let mut loaded = LOADED.get_or_init(Default::default).lock().unwrap_or_else(|e| e.into_inner());
    let lib = match loaded.get(&path) {
        Some(lib) => lib.clone(),
        None => {
            // SAFETY: the library is built by `cargo_cdylib` from generated code (no initializers
            // beyond Rust's own); loading runs no user code.
            let lib = unsafe { libloading::Library::new(&path) }.map_err(|e| CodegenError::Unsupported {
                what: format!("loading {}", path.display()),
                why: e.to_string(),
            })?;
            let lib = Arc::new(lib);
            loaded.insert(path.clone(), lib.clone());
            lib
        }
    };
    drop(loaded);
    let mut words = [0u64; 4];
    {
        // SAFETY: `torsion_sys_words` is generated with exactly this signature (emit::lib_rs).
        let f: libloading::Symbol<extern "C" fn(*mut u64)> = unsafe {
            lib.get(format!("torsion_{NAME}_words\0").as_bytes())
        }
        .map_err(|e| CodegenError::Unsupported {
            what: format!("{}: torsion_{NAME}_words", path.display()),
            why: e.to_string(),
        })?;
        f(words.as_mut_ptr());
    }
    let want = [params_words(l), vars_words(l), ports_words(l.ins.len()), ports_words(l.outs.len())];
    if words != want {
        return Err(CodegenError::Unsupported {
            what: format!("the cached library {}", path.display()),
            why: format!("its structs have {words:?} words, this structure {want:?}: delete the cache folder"),
        });
    }
    Ok(Compiled { lib, words, key, cached, path })
}

fn params_words(l: &Lowered) -> u64 {
    2 + l.units.iter().flat_map(|u| &u.params).map(|f| f.values.len() as u64).sum::<u64>()
}
fn vars_words(l: &Lowered) -> u64 {
    1 + l.units.iter().flat_map(|u| &u.vars).map(|f| f.values.len() as u64).sum::<u64>()
}
fn ports_words(n: usize) -> u64 {
    n.max(1) as u64
}

/// The code generation flags of the library for this machine (part of the cache key): on x86-64
/// with SSE4.1, `+sse4.1`, so that `floor` and `round` (the encoder, the quantizer) are
/// instructions instead of calls — both are exact, so the numbers are those of the default target.
fn host_flags() -> Vec<String> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("sse4.1") {
        return vec!["-C".into(), "target-feature=+sse4.1".into()];
    }
    vec![]
}

/// `cargo rustc --release --features std --lib --crate-type cdylib -- FLAGS` of the crate in `src`.
fn cargo_cdylib(src: &Path, target: &Path, flags: &[String]) -> Result<PathBuf, CodegenError> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = Command::new(&cargo)
        .args(["rustc", "--release", "--quiet", "--features", "std", "--lib", "--crate-type", "cdylib", "--manifest-path"])
        .arg(src.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(target)
        .arg("--")
        .args(flags)
        .output()
        .map_err(|e| CodegenError::Unsupported {
            what: "--compiled".into(),
            why: if e.kind() == std::io::ErrorKind::NotFound {
                format!(
                    "no Rust toolchain: '{}' was not found (install Rust with rustup, https://rustup.rs, or set CARGO to \
                     the cargo program); the generated code is built with it",
                    cargo.to_string_lossy()
                )
            } else {
                format!("running '{}': {e}", cargo.to_string_lossy())
            },
        })?;
    if !out.status.success() {
        return Err(CodegenError::Unsupported {
            what: format!("building the generated code in {}", src.display()),
            why: format!("cargo failed: {}", torsion_core::clip_text(&String::from_utf8_lossy(&out.stderr), 4000)),
        });
    }
    Ok(target.join("release").join(lib_file()))
}

type RecordFn = extern "C" fn(*mut f64, *const f64, *mut f64, u64, u64, u64) -> u64;

/// The `State`, `In` and `Out` words of a run of `l` from `t0`.
struct Buffers {
    state: Vec<f64>,
    input: Vec<f64>,
    out: Vec<f64>,
}

impl Compiled {
    fn buffers(&self, l: &Lowered) -> Buffers {
        let mut state: Vec<f64> = Vec::with_capacity((self.words[0] + self.words[1]) as usize);
        state.push(l.t0);
        state.push(l.h);
        state.extend(l.units.iter().flat_map(|u| &u.params).flat_map(|f| f.values.iter().copied()));
        state.push(0.0); // k = 0 (the u64 0 and the f64 0.0 have the same bits)
        state.extend(l.units.iter().flat_map(|u| &u.vars).flat_map(|f| f.values.iter().copied()));
        let mut input: Vec<f64> = l.ins.iter().map(|p| p.start).collect();
        input.resize(self.words[2] as usize, 0.0);
        Buffers { state, input, out: vec![0.0; self.words[3] as usize] }
    }

    fn symbol<T: Copy>(&self, name: &str) -> Result<T, CodegenError> {
        // SAFETY: every caller names a function generated with exactly the signature `T`
        // (emit::lib_rs); the library stays loaded while `self` (its `Arc`) lives, and the
        // pointer copied out is only called through `self` or a [`Prepared`] holding it.
        unsafe { self.lib.get::<T>(format!("torsion_{NAME}_{name}\0").as_bytes()) }.map(|s| *s).map_err(|e| {
            CodegenError::Unsupported {
                what: format!("{}: torsion_{NAME}_{name}", self.path.display()),
                why: e.to_string(),
            }
        })
    }

    /// Run `l` (the lowering of the description `desc` this library was loaded for) from `t0`
    /// for `steps` base steps into a recorder of `desc`'s recording.
    pub fn run(&self, desc: &SystemDesc, l: &Lowered, steps: u64) -> Result<Recorder, CodegenError> {
        let p = Prepared { record: self.symbol("record")?, c: self.clone(), l: l.clone() };
        let Buffers { state, input, .. } = self.buffers(l);
        p.record(desc, &Values { state, input }, steps, None)
    }

    /// The outputs of `l` at `t0 + steps·h` (no recording: the benchmark's loop), by the
    /// library's `torsion_sys_run`.
    pub fn run_final(&self, l: &Lowered, steps: u64) -> Result<Vec<f64>, CodegenError> {
        let Buffers { mut state, input, mut out } = self.buffers(l);
        type RunFn = extern "C" fn(*mut f64, *const f64, *mut f64, u64);
        let run: RunFn = self.symbol("run")?;
        run(state.as_mut_ptr(), input.as_ptr(), out.as_mut_ptr(), steps + 1);
        out.truncate(l.outs.len());
        Ok(out)
    }
}

/// The generated code of one structure, built and loaded once, run for any description of that
/// structure with its own values: the rows of a Monte Carlo study, a script's runs. Per run only
/// the description's values are lowered (the master's system at `t0`: [`lower`]) into the
/// `torsion_sys_state` words; nothing is generated, hashed or built.
#[derive(Clone)]
pub struct Prepared {
    c: Compiled,
    l: Lowered,
    record: RecordFn,
}

impl std::fmt::Debug for Prepared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Prepared {{ key: {}, library: {} }}", self.c.key, self.c.path.display())
    }
}

/// The words of one run: `torsion_sys_state` (parameters, `k`, state) and `torsion_sys_in`.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    /// `State` words: `t0`, `h`, the parameters, `k` (0), the state.
    pub state: Vec<f64>,
    /// `In` words (the start values of the inputs).
    pub input: Vec<f64>,
}

/// The base steps between two looks at the clock of a run (and the steps of one call).
pub const CLOCK_EVERY: u64 = 1024;

/// Why a [`Prepared`] run stopped.
#[derive(Debug)]
pub enum Stop {
    /// An error (not finite, another structure, the sink's).
    Error(CodegenError),
    /// The deadline passed.
    Deadline,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Error(e) => e.fmt(f),
            Stop::Deadline => f.write_str("stopped: the time limit was reached"),
        }
    }
}

impl From<CodegenError> for Stop {
    fn from(e: CodegenError) -> Self {
        Stop::Error(e)
    }
}

impl Prepared {
    /// Lower `desc`, build its structure (once per cache key) and load it.
    pub fn new(desc: &SystemDesc, cache: &Cache) -> Result<Prepared, CodegenError> {
        let l = lower(desc, None)?;
        let c = load(&l, cache)?;
        Ok(Prepared { record: c.symbol("record")?, c, l })
    }

    /// The loaded library.
    pub fn compiled(&self) -> &Compiled {
        &self.c
    }

    /// The lowering of `desc`, which must have the structure this was prepared for (every check
    /// of [`lower`] and a comparison of the generated code's structure).
    pub fn lower(&self, desc: &SystemDesc) -> Result<Lowered, CodegenError> {
        let l = lower(desc, None)?;
        if !same_structure(&l, &self.l) {
            return Err(CodegenError::Unsupported {
                what: "a description of another structure".into(),
                why: "the compiled library was built for other kinds, connections or recorded variables; prepare it \
                      again"
                    .into(),
            });
        }
        Ok(l)
    }

    /// The values of `desc`, a description of the structure this was prepared for with other
    /// parameter values (a study's row): [`crate::lower::state_words`], the fast path of
    /// [`Prepared::lower`] (the same numbers; the connections and the recording are the prepared
    /// description's and are not compared again).
    pub fn values(&self, desc: &SystemDesc) -> Result<Values, CodegenError> {
        let (state, input) = crate::lower::state_words(desc, &self.l)?;
        let want = (self.c.words[0] + self.c.words[1]) as usize;
        if state.len() != want {
            return Err(CodegenError::Unsupported {
                what: "a description of another structure".into(),
                why: format!("its state has {} words, the library's {want}", state.len()),
            });
        }
        let mut input = input;
        input.resize(self.c.words[2] as usize, 0.0);
        Ok(Values { state, input })
    }

    /// The values of a lowering (of a description of this structure: [`Prepared::lower`]).
    pub fn values_of(&self, l: &Lowered) -> Values {
        let Buffers { state, input, .. } = self.c.buffers(l);
        Values { state, input }
    }

    /// Run `l` (from [`Prepared::lower`]) for `steps` base steps: `sink(ks, ts, rows, stride)`
    /// for each piece of rows of the recorder's grid (every `every`-th step and the last; row `r`
    /// at step `ks[r]`, time `ts[r]`, its outputs in the order of the recording at
    /// `rows[r * stride..]`, checked finite); the deadline is looked at every [`CLOCK_EVERY`] steps.
    pub fn run_rows(
        &self,
        v: &Values,
        steps: u64,
        every: u64,
        deadline: Option<std::time::Instant>,
        mut sink: impl FnMut(&[u64], &[f64], &[f64], usize) -> Result<(), CodegenError>,
    ) -> Result<(), Stop> {
        let every = every.max(1);
        let (mut state, input) = (v.state.clone(), &v.input);
        let (t0, h) = (state[0], state[1]);
        let l = &self.l;
        let ncols = l.outs.len();
        let stride = self.c.words[3] as usize;
        let chunk = CLOCK_EVERY;
        let cap = (chunk / every + 2) as usize;
        let mut rows = vec![0.0; cap * stride];
        let (mut ks, mut ts) = (Vec::with_capacity(cap), Vec::with_capacity(cap));
        let mut k0 = 0u64;
        while k0 <= steps {
            if deadline.is_some_and(|d| std::time::Instant::now() >= d) {
                return Err(Stop::Deadline);
            }
            let n = chunk.min(steps + 1 - k0);
            let m = (self.record)(state.as_mut_ptr(), input.as_ptr(), rows.as_mut_ptr(), n, every, steps) as usize;
            // the ks of the rows written: the multiples of `every` in k0..k0 + n, and the last
            ks.clear();
            ks.extend((k0.div_ceil(every) * every..k0 + n).step_by(every as usize));
            if ks.len() < m {
                ks.push(steps);
            }
            ts.clear();
            ts.extend(ks.iter().map(|&k| t0 + (k as i64 as f64) * h));
            debug_assert_eq!(ks.len(), m, "rows of the grid");
            // x·0 is 0 for a finite x, NaN otherwise: one pass over the piece without branches
            let finite = rows[..m * stride].iter().fold(0.0, |acc, &x| acc + x * 0.0) == 0.0;
            for (r, &t) in ts.iter().enumerate().filter(|_| !finite) {
                let out = &rows[r * stride..r * stride + ncols];
                if let Some(c) = out.iter().position(|x| !x.is_finite()) {
                    return Err(Stop::Error(CodegenError::Unsupported {
                        what: format!("the compiled run: column '{}' = {} at t = {t} s", l.outs[c].name, out[c]),
                        why: "a value is not finite (the interpreted run names the instance that made it)".into(),
                    }));
                }
            }
            sink(&ks, &ts, &rows[..m * stride], stride)?;
            k0 += n;
        }
        Ok(())
    }

    /// Run `desc` (its values `v`) for `steps` base steps into a recorder of its recording.
    pub fn record(
        &self,
        desc: &SystemDesc,
        v: &Values,
        steps: u64,
        deadline: Option<std::time::Instant>,
    ) -> Result<Recorder, CodegenError> {
        let every = desc.recording.every.max(1);
        let mut rec = desc.recorder((steps / every) as usize + 2);
        match self.run_rows(v, steps, every, deadline, |ks, ts, rows, stride| Ok(rec.push_rows(ks, ts, rows, stride)?))
        {
            Ok(()) => Ok(rec),
            Err(Stop::Error(e)) => Err(e),
            Err(Stop::Deadline) => Err(CodegenError::Unsupported {
                what: "the compiled run".into(),
                why: "stopped: the time limit was reached".into(),
            }),
        }
    }
}

/// Whether two lowerings have the same generated code (kinds, laws, fields, wiring, ports).
fn same_structure(a: &Lowered, b: &Lowered) -> bool {
    let fields = |x: &[crate::lower::Field], y: &[crate::lower::Field]| {
        x.len() == y.len() && x.iter().zip(y).all(|(f, g)| f.name == g.name && f.dims == g.dims)
    };
    a.units.len() == b.units.len()
        && a.units.iter().zip(&b.units).all(|(u, v)| {
            u.id == v.id
                && u.kind == v.kind
                && u.law == v.law
                && fields(&u.params, &v.params)
                && fields(&u.vars, &v.vars)
                && u.inputs == v.inputs
                && u.reads == v.reads
        })
        && a.ins.len() == b.ins.len()
        && a.ins.iter().zip(&b.ins).all(|(p, q)| p.name == q.name && p.source == q.source)
        && a.outs.len() == b.outs.len()
        && a.outs.iter().zip(&b.outs).all(|(p, q)| p.name == q.name && p.source == q.source)
}

/// The rows of a study by the generated code ([`torsion_master::study::RowEngine`]): one
/// [`Prepared`] for every row; a row whose values are not finite, or that cannot be lowered, is
/// left to the master, so the table is the master's byte for byte.
#[derive(Debug)]
pub struct StudyEngine {
    p: Prepared,
    ran: std::sync::atomic::AtomicUsize,
}

impl StudyEngine {
    /// The engine of `desc`'s structure (built once per cache key).
    pub fn new(desc: &SystemDesc, cache: &Cache) -> Result<StudyEngine, CodegenError> {
        Ok(StudyEngine { p: Prepared::new(desc, cache)?, ran: Default::default() })
    }

    /// The rows this engine ran to their end (the others went to the master).
    pub fn rows_run(&self) -> usize {
        self.ran.load(std::sync::atomic::Ordering::Relaxed)
    }
}

impl torsion_master::study::RowEngine for StudyEngine {
    fn run(
        &self,
        desc: &SystemDesc,
        t_end: f64,
        mut obs: torsion_master::study::MetricsObserver,
        deadline: Option<torsion_master::study::Deadline>,
    ) -> torsion_master::study::EngineRun {
        use torsion_master::study::EngineRun;
        let Ok(steps) = desc.steps_to(t_end) else { return EngineRun::Master };
        let Ok(v) = self.p.values(desc) else { return EngineRun::Master };
        // the observer's paths as columns of the recording
        let cols: Option<Vec<usize>> =
            obs.paths().map(|p| desc.recording.vars.iter().position(|r| r.path == p)).collect();
        let Some(cols) = cols else { return EngineRun::Master };
        let r = self.p.run_rows(&v, steps, desc.recording.every, deadline.map(|d| d.at), |ks, ts, rows, stride| {
            Ok(obs.push_rows(ks, ts, rows, stride, &cols)?)
        });
        match r {
            Ok(()) => {
                self.ran.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                EngineRun::Done(obs)
            }
            Err(Stop::Deadline) => EngineRun::Stopped,
            Err(Stop::Error(_)) => EngineRun::Master,
        }
    }
}

/// Lower, load (building once per structure) and run `desc` to `t_end` into its recorder.
pub fn simulate(desc: &SystemDesc, t_end: f64, cache: &Cache) -> Result<(Recorder, Compiled), CodegenError> {
    let (rec, p) = simulate_until(desc, t_end, cache, None).map_err(|e| match e {
        Stop::Error(e) => e,
        Stop::Deadline => unreachable!("no deadline"),
    })?;
    Ok((rec, p.c))
}

/// [`simulate`] within a deadline (looked at every [`CLOCK_EVERY`] steps): a script's run under
/// `torsion run --compiled`. Returns the prepared library too, for more runs of the structure.
pub fn simulate_until(
    desc: &SystemDesc,
    t_end: f64,
    cache: &Cache,
    deadline: Option<std::time::Instant>,
) -> Result<(Recorder, Prepared), Stop> {
    if desc.recording.vars.is_empty() {
        return Err(Stop::Error(
            torsion_master::Error::Recorder { what: "nothing is recorded: the recording has no variables".into() }
                .into(),
        ));
    }
    let steps = desc.steps_to(t_end).map_err(CodegenError::from)?;
    let p = Prepared::new(desc, cache)?;
    let v = p.values_of(&p.l);
    let every = desc.recording.every.max(1);
    let mut rec = desc.recorder((steps / every) as usize + 2);
    p.run_rows(&v, steps, every, deadline, |ks, ts, rows, stride| Ok(rec.push_rows(ks, ts, rows, stride)?))?;
    Ok((rec, p))
}
