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
    let key = format!("{:016x}", fnv(&[TORSION_VERSION, lib_rs.as_str(), toml.as_str(), kernels]));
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
        let built = cargo_cdylib(&src, &target)?;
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

/// `cargo rustc --release --features std --lib --crate-type cdylib` of the crate in `src`.
fn cargo_cdylib(src: &Path, target: &Path) -> Result<PathBuf, CodegenError> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = Command::new(&cargo)
        .args(["rustc", "--release", "--quiet", "--features", "std", "--lib", "--crate-type", "cdylib", "--manifest-path"])
        .arg(src.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(target)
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

type StepFn = extern "C" fn(*mut f64, *const f64, *mut f64);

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

    fn step_fn(&self) -> Result<libloading::Symbol<'_, StepFn>, CodegenError> {
        // SAFETY: `torsion_sys_step` is generated with exactly this signature (pointers to the
        // generated `State`, `In`, `Out`); callers pass buffers of their words (checked in `load`).
        unsafe { self.lib.get(format!("torsion_{NAME}_step\0").as_bytes()) }.map_err(|e| CodegenError::Unsupported {
            what: format!("{}: torsion_{NAME}_step", self.path.display()),
            why: e.to_string(),
        })
    }

    /// Run `l` (the lowering of the description `desc` this library was loaded for) from `t0`
    /// for `steps` base steps into a recorder of `desc`'s recording.
    pub fn run(&self, desc: &SystemDesc, l: &Lowered, steps: u64) -> Result<Recorder, CodegenError> {
        let Buffers { mut state, input, mut out } = self.buffers(l);
        let ncols = l.outs.len();
        let step = self.step_fn()?;
        let every = desc.recording.every.max(1);
        let rows = (steps / every) as usize + 2;
        let mut rec = desc.recorder(rows);
        let aliases: Vec<String> = rec.aliases().map(str::to_string).collect();
        for k in 0..=steps {
            step(state.as_mut_ptr(), input.as_ptr(), out.as_mut_ptr());
            if k % every == 0 || k == steps {
                let t = l.t0 + (k as i64 as f64) * l.h;
                if let Some(j) = out[..ncols].iter().position(|x| !x.is_finite()) {
                    return Err(CodegenError::Unsupported {
                        what: format!("the compiled run: column '{}' = {} at t = {t} s", aliases[j], out[j]),
                        why: "a value is not finite (the interpreted run names the instance that made it)".into(),
                    });
                }
                rec.push_row(k, t, &out[..ncols])?;
            }
        }
        Ok(rec)
    }

    /// The outputs of `l` at `t0 + steps·h` (no recording: the benchmark's loop), by the
    /// library's `torsion_sys_run`.
    pub fn run_final(&self, l: &Lowered, steps: u64) -> Result<Vec<f64>, CodegenError> {
        let Buffers { mut state, input, mut out } = self.buffers(l);
        type RunFn = extern "C" fn(*mut f64, *const f64, *mut f64, u64);
        // SAFETY: `torsion_sys_run` is generated with exactly this signature; the buffers have
        // the words of the generated `State`, `In`, `Out` (checked in `load`).
        let run: libloading::Symbol<RunFn> = unsafe { self.lib.get(format!("torsion_{NAME}_run\0").as_bytes()) }
            .map_err(|e| CodegenError::Unsupported {
                what: format!("{}: torsion_{NAME}_run", self.path.display()),
                why: e.to_string(),
            })?;
        run(state.as_mut_ptr(), input.as_ptr(), out.as_mut_ptr(), steps + 1);
        out.truncate(l.outs.len());
        Ok(out)
    }
}

/// Lower, load (building once per structure) and run `desc` to `t_end` into its recorder.
pub fn simulate(desc: &SystemDesc, t_end: f64, cache: &Cache) -> Result<(Recorder, Compiled), CodegenError> {
    if desc.recording.vars.is_empty() {
        return Err(torsion_master::Error::Recorder {
            what: "nothing is recorded: the recording has no variables".into(),
        }
        .into());
    }
    let steps = desc.steps_to(t_end)?;
    let l = lower(desc, None)?;
    let c = load(&l, cache)?;
    let rec = c.run(desc, &l, steps)?;
    Ok((rec, c))
}
