//! Fuzzing of the FMI 2.0 and FMI 3.0 ABI of the real cdylib (issue 14): random
//! call sequences with random arguments — null pointers, unknown value
//! references, non-finite and out-of-range values, wrong communication points
//! and step sizes, FMU-state pointers that are empty, freed with their instance
//! or foreign, serialized states with a flipped byte or cut short, wrong
//! instantiation tokens — run against `libtorsion_fmi.so` loaded with `dlopen`
//! in a child process (this test binary re-run with `TORSION_FMI_FUZZ_JOB`).
//! A reference model (the FMI state machine and the native block,
//! `torsion_core::Instance`) predicts every call. Asserted for every sequence:
//!
//! - the child exits normally (no crash, no abort, no panic across the ABI);
//! - every call the model calls illegal (state mask, invalid pointer, bad
//!   argument, or refused by the native block) returns Error, every other call OK;
//! - every value read from the FMU equals the native block's bit for bit.
//!
//! A second test runs 1000 instantiate / init / get-state / step / free cycles
//! per FMI version in a child and bounds the growth of its resident memory.
//!
//! `cargo test` runs 24 sequences per FMI version (seconds); more with
//! `TORSION_FMI_FUZZ_CASES=N cargo test -p torsion-fmi --test abi_fuzz` (docs/fmi.md).
#![allow(unsafe_code)] // calls the raw FMI ABI of the cdylib (dlopen/dlsym), as an importer does

use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::ffi::{c_char, c_int, c_void, CString};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use torsion_core::{Instance, Snapshot, ValueRef};
use torsion_fmi::{prepare, Prepared, Settings};

const JOB_ENV: &str = "TORSION_FMI_FUZZ_JOB";
const KINDS: [&str; 4] = ["Saturation", "TwoMass", "Encoder", "IP"];
const SLOTS: usize = 3;
const ERR: i32 = 3;

/// A communication step size, relative to the nominal one.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
enum Step {
    Nominal,
    Half,
    Zero,
    Negative,
    NaN,
    Inf,
}

impl Step {
    fn size(self, nominal: f64) -> f64 {
        match self {
            Step::Nominal => nominal,
            Step::Half => nominal / 2.0,
            Step::Zero => 0.0,
            Step::Negative => -nominal,
            Step::NaN => f64::NAN,
            Step::Inf => f64::INFINITY,
        }
    }
}

/// Damage to a serialized state before it is deserialized.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
enum Damage {
    None,
    Flip { at: usize, mask: u8 },
    Cut { keep: usize },
}

/// A call for the child (`f64` as bits: JSON has no NaN). The model sets the time of a `DoStep`.
#[derive(Debug, Clone, Serialize, Deserialize)]
enum Call {
    /// Free the current instance (if any), instantiate a new one.
    Instantiate {
        good_token: bool,
        null_name: bool,
    },
    Free,
    /// FMI 2.0: SetupExperiment + EnterInitializationMode; FMI 3.0: EnterInitializationMode.
    EnterInit {
        start: u64,
    },
    ExitInit,
    SetReal {
        vr: u32,
        value: u64,
    },
    GetReal {
        vr: u32,
    },
    /// GetReal with null arrays and n = 1.
    GetNull,
    /// The real outputs at once.
    GetOutputs,
    /// DoStep at the instance's time `t` (set by the model), or 1 s later if `late`.
    DoStep {
        late: bool,
        t: u64,
        h: Step,
    },
    /// DoStep on a pointer that is not an instance.
    DoStepForeign,
    Terminate,
    Reset,
    GetState {
        slot: usize,
    },
    SetState {
        slot: usize,
    },
    SetForeignState,
    FreeState {
        slot: usize,
    },
    /// Serialize slot `from`, damage the bytes, deserialize into slot `to`.
    Deserialize {
        from: usize,
        to: usize,
        damage: Damage,
    },
    /// GetDirectionalDerivative.
    Unsupported,
}

#[derive(Debug, Serialize, Deserialize)]
struct Job {
    fmi: u32,
    lib: PathBuf,
    resources: String,
    token: String,
    calls: Vec<Call>,
    outputs: Vec<u32>,
    h: f64,
    /// Leak check instead of calls: this many cycles (after 50 warm-up cycles).
    cycles: usize,
}

#[derive(Debug, Serialize, Deserialize, Default)]
struct Outcome {
    status: Vec<i32>,
    /// Values read (bits), per call.
    values: Vec<Vec<u64>>,
    rss_kb: Vec<u64>,
}

// ───────────────────────── the child: calls the cdylib ─────────────────────────

extern "C" {
    fn dlopen(file: *const c_char, mode: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, name: *const c_char) -> *mut c_void;
}

type P = *mut c_void;
type Vr = *const u32;

struct Abi {
    fmi: u32,
    lib: P,
}

extern "C" fn log2(_: P, _: *const c_char, _: c_int, _: *const c_char, _: *const c_char) {}
extern "C" fn log3(_: P, _: c_int, _: *const c_char, _: *const c_char) {}

#[repr(C)]
struct Callbacks2 {
    logger: extern "C" fn(P, *const c_char, c_int, *const c_char, *const c_char),
    alloc: usize,
    free: usize,
    step_finished: usize,
    env: usize,
}

static CALLBACKS2: Callbacks2 = Callbacks2 { logger: log2, alloc: 0, free: 0, step_finished: 0, env: 0 };

impl Abi {
    unsafe fn open(fmi: u32, p: &Path) -> Abi {
        let c = CString::new(p.to_string_lossy().as_bytes()).unwrap();
        let lib = dlopen(c.as_ptr(), 2); // RTLD_NOW
        assert!(!lib.is_null(), "dlopen {} failed", p.display());
        Abi { fmi, lib }
    }
    /// The exported function `name` as the function-pointer type `F` of the FMI header.
    unsafe fn f<F: Copy>(&self, name: &str) -> F {
        let c = CString::new(name).unwrap();
        let p = dlsym(self.lib, c.as_ptr());
        assert!(!p.is_null(), "{name} not exported");
        std::mem::transmute_copy(&p)
    }
    /// `fmi2<f>` / `fmi3<f>`; the FMU-state functions differ in case (fmi2GetFMUstate, fmi2DeSerializeFMUstate).
    fn n(&self, f: &str) -> String {
        if self.fmi == 2 {
            format!("fmi2{f}").replace("FMUState", "FMUstate").replace("Deserialize", "DeSerialize")
        } else {
            format!("fmi3{f}")
        }
    }
    unsafe fn instantiate(&self, name: *const c_char, token: &CString, res: &CString) -> P {
        if self.fmi == 2 {
            type F = unsafe extern "C" fn(
                *const c_char,
                c_int,
                *const c_char,
                *const c_char,
                *const Callbacks2,
                c_int,
                c_int,
            ) -> P;
            self.f::<F>("fmi2Instantiate")(name, 1, token.as_ptr(), res.as_ptr(), &CALLBACKS2, 0, 0)
        } else {
            type L = extern "C" fn(P, c_int, *const c_char, *const c_char);
            type F = unsafe extern "C" fn(
                *const c_char,
                *const c_char,
                *const c_char,
                u8,
                u8,
                u8,
                u8,
                Vr,
                usize,
                P,
                L,
                P,
            ) -> P;
            let f = self.f::<F>("fmi3InstantiateCoSimulation");
            f(
                name,
                token.as_ptr(),
                res.as_ptr(),
                0,
                0,
                0,
                0,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                log3,
                std::ptr::null_mut(),
            )
        }
    }
    unsafe fn free(&self, c: P) {
        self.f::<unsafe extern "C" fn(P)>(&self.n("FreeInstance"))(c)
    }
    unsafe fn simple(&self, name: &str, c: P) -> c_int {
        self.f::<unsafe extern "C" fn(P) -> c_int>(&self.n(name))(c)
    }
    unsafe fn enter_init(&self, c: P, start: f64) -> c_int {
        if self.fmi == 2 {
            let setup = self.f::<unsafe extern "C" fn(P, c_int, f64, f64, c_int, f64) -> c_int>("fmi2SetupExperiment");
            match setup(c, 0, 0.0, start, 0, 0.0) {
                0 => self.simple("EnterInitializationMode", c),
                s => s,
            }
        } else {
            self.f::<unsafe extern "C" fn(P, u8, f64, f64, u8, f64) -> c_int>("fmi3EnterInitializationMode")(
                c, 0, 0.0, start, 0, 0.0,
            )
        }
    }
    unsafe fn get_real(&self, c: P, vr: Vr, out: *mut f64, n: usize) -> c_int {
        if self.fmi == 2 {
            self.f::<unsafe extern "C" fn(P, Vr, usize, *mut f64) -> c_int>("fmi2GetReal")(c, vr, n, out)
        } else {
            self.f::<unsafe extern "C" fn(P, Vr, usize, *mut f64, usize) -> c_int>("fmi3GetFloat64")(c, vr, n, out, n)
        }
    }
    unsafe fn set_real(&self, c: P, vr: u32, x: f64) -> c_int {
        if self.fmi == 2 {
            self.f::<unsafe extern "C" fn(P, Vr, usize, *const f64) -> c_int>("fmi2SetReal")(c, &vr, 1, &x)
        } else {
            self.f::<unsafe extern "C" fn(P, Vr, usize, *const f64, usize) -> c_int>("fmi3SetFloat64")(c, &vr, 1, &x, 1)
        }
    }
    unsafe fn do_step(&self, c: P, t: f64, h: f64) -> c_int {
        if self.fmi == 2 {
            self.f::<unsafe extern "C" fn(P, f64, f64, c_int) -> c_int>("fmi2DoStep")(c, t, h, 1)
        } else {
            type F = unsafe extern "C" fn(P, f64, f64, u8, *mut u8, *mut u8, *mut u8, *mut f64) -> c_int;
            let (mut a, mut b, mut e, mut l) = (0u8, 0u8, 0u8, 0.0);
            self.f::<F>("fmi3DoStep")(c, t, h, 1, &mut a, &mut b, &mut e, &mut l)
        }
    }
    unsafe fn state_slot(&self, f: &str, c: P, s: *mut P) -> c_int {
        self.f::<unsafe extern "C" fn(P, *mut P) -> c_int>(&self.n(f))(c, s)
    }
    unsafe fn set_state(&self, c: P, s: P) -> c_int {
        self.f::<unsafe extern "C" fn(P, P) -> c_int>(&self.n("SetFMUState"))(c, s)
    }
    unsafe fn serialize(&self, c: P, s: P) -> Result<Vec<u8>, c_int> {
        let size = self.f::<unsafe extern "C" fn(P, P, *mut usize) -> c_int>(&self.n("SerializedFMUStateSize"));
        let ser = self.f::<unsafe extern "C" fn(P, P, *mut u8, usize) -> c_int>(&self.n("SerializeFMUState"));
        let mut n = 0usize;
        match size(c, s, &mut n) {
            0 => {}
            e => return Err(e),
        }
        let mut b = vec![0u8; n];
        match ser(c, s, b.as_mut_ptr(), n) {
            0 => Ok(b),
            e => Err(e),
        }
    }
    unsafe fn deserialize(&self, c: P, b: &[u8], s: *mut P) -> c_int {
        self.f::<unsafe extern "C" fn(P, *const u8, usize, *mut P) -> c_int>(&self.n("DeserializeFMUState"))(
            c,
            b.as_ptr(),
            b.len(),
            s,
        )
    }
    unsafe fn unsupported(&self, c: P) -> c_int {
        let (u, k, mut out) = (0u32, 0u32, 0.0);
        if self.fmi == 2 {
            type F = unsafe extern "C" fn(P, Vr, usize, Vr, usize, *const f64, *mut f64) -> c_int;
            self.f::<F>("fmi2GetDirectionalDerivative")(c, &u, 1, &k, 1, &1.0, &mut out)
        } else {
            type F = unsafe extern "C" fn(P, Vr, usize, Vr, usize, *const f64, usize, *mut f64, usize) -> c_int;
            self.f::<F>("fmi3GetDirectionalDerivative")(c, &u, 1, &k, 1, &1.0, 1, &mut out, 1)
        }
    }
}

fn rss_kb() -> u64 {
    let s = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    s.split_whitespace().nth(1).and_then(|x| x.parse::<u64>().ok()).unwrap_or(0) * 4
}

unsafe fn child(job: &Job) -> Outcome {
    let abi = Abi::open(job.fmi, &job.lib);
    let token = CString::new(job.token.clone()).unwrap();
    let bad = CString::new("{bad}").unwrap();
    let res = CString::new(job.resources.clone()).unwrap();
    let name = c"fuzz";
    let mut out = Outcome::default();
    if job.cycles > 0 {
        for k in 0..job.cycles + 50 {
            if k == 50 {
                out.rss_kb.push(rss_kb());
            }
            let c = abi.instantiate(name.as_ptr(), &token, &res);
            assert!(!c.is_null());
            assert_eq!(abi.enter_init(c, 0.0), 0);
            assert_eq!(abi.simple("ExitInitializationMode", c), 0);
            let mut s: P = std::ptr::null_mut();
            assert_eq!(abi.state_slot("GetFMUState", c, &mut s), 0); // never freed: goes with the instance
            assert_eq!(abi.do_step(c, 0.0, job.h), 0);
            abi.free(c);
        }
        out.rss_kb.push(rss_kb());
        return out;
    }
    let mut c: P = std::ptr::null_mut();
    let mut slots: [P; SLOTS] = [std::ptr::null_mut(); SLOTS];
    let f = f64::from_bits;
    for call in &job.calls {
        let mut vals = Vec::new();
        let status = match *call {
            Call::Instantiate { good_token, null_name } => {
                if !c.is_null() {
                    abi.free(c);
                }
                let n = if null_name { std::ptr::null() } else { name.as_ptr() };
                c = abi.instantiate(n, if good_token { &token } else { &bad }, &res);
                if c.is_null() {
                    ERR
                } else {
                    0
                }
            }
            Call::Free => {
                abi.free(c);
                c = std::ptr::null_mut();
                0
            }
            Call::EnterInit { start } => abi.enter_init(c, f(start)),
            Call::ExitInit => abi.simple("ExitInitializationMode", c),
            Call::SetReal { vr, value } => abi.set_real(c, vr, f(value)),
            Call::GetReal { vr } => {
                let mut x = f64::NAN;
                let s = abi.get_real(c, &vr, &mut x, 1);
                if s == 0 {
                    vals.push(x.to_bits());
                }
                s
            }
            Call::GetNull => abi.get_real(c, std::ptr::null(), std::ptr::null_mut(), 1),
            Call::GetOutputs => {
                let mut x = vec![0.0; job.outputs.len()];
                let s = abi.get_real(c, job.outputs.as_ptr(), x.as_mut_ptr(), x.len());
                if s == 0 {
                    vals = x.iter().map(|v| v.to_bits()).collect();
                }
                s
            }
            Call::DoStep { late, t, h } => abi.do_step(c, f(t) + if late { 1.0 } else { 0.0 }, h.size(job.h)),
            Call::DoStepForeign => abi.do_step(0x1000 as P, 0.0, job.h),
            Call::Terminate => abi.simple("Terminate", c),
            Call::Reset => abi.simple("Reset", c),
            Call::GetState { slot } => abi.state_slot("GetFMUState", c, &mut slots[slot]),
            Call::SetState { slot } => abi.set_state(c, slots[slot]),
            Call::SetForeignState => abi.set_state(c, 0x2000 as P),
            Call::FreeState { slot } => abi.state_slot("FreeFMUState", c, &mut slots[slot]),
            Call::Deserialize { from, to, damage } => match abi.serialize(c, slots[from]) {
                Err(e) => e,
                Ok(mut b) => {
                    match damage {
                        Damage::None => {}
                        Damage::Flip { at, mask } => {
                            let i = at % b.len();
                            b[i] ^= mask.max(1);
                        }
                        Damage::Cut { keep } => b.truncate(keep % b.len()),
                    }
                    abi.deserialize(c, &b, &mut slots[to])
                }
            },
            Call::Unsupported => abi.unsupported(c),
        };
        out.status.push(status);
        out.values.push(vals);
    }
    out
}

/// The child's entry: does nothing unless the parent set `TORSION_FMI_FUZZ_JOB`.
#[test]
fn fuzz_child_entry() {
    let Some(path) = std::env::var_os(JOB_ENV) else { return };
    let job: Job = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    // SAFETY: the library is the checked torsion-fmi cdylib; the function types follow the FMI headers.
    let out = unsafe { child(&job) };
    std::fs::write(Path::new(&path).with_extension("out.json"), serde_json::to_vec(&out).unwrap()).unwrap();
}

// ───────────────────────── the parent: model, generator, comparison ─────────────────────────

/// The FMI state of the model.
#[derive(Debug, Clone, Copy, PartialEq)]
enum St {
    Instantiated,
    Init,
    Step,
    Terminated,
    Error,
}

#[derive(Clone)]
enum Slot {
    Empty,
    Saved(St, Snapshot),
    /// Freed with its instance: the pointer the child still holds is invalid.
    Dangling,
}

struct Fmu {
    prepared: Prepared,
    dir: PathBuf,
    outputs: Vec<u32>,
    h: f64,
}

fn scratch() -> &'static Path {
    static D: OnceLock<PathBuf> = OnceLock::new();
    D.get_or_init(|| {
        let exe = std::env::current_exe().unwrap();
        let d = exe.parent().unwrap().join("abi_fuzz_work");
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

fn fmus() -> &'static Vec<Fmu> {
    static F: OnceLock<Vec<Fmu>> = OnceLock::new();
    F.get_or_init(|| {
        KINDS
            .iter()
            .map(|k| {
                let prepared = prepare(k, &Settings::new()).unwrap();
                let dir = scratch().join(format!("{k}_resources"));
                prepared.write_resources(&dir).unwrap();
                let spec = &prepared.spec;
                let outputs = spec
                    .vars
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| {
                        v.causality == torsion_core::Causality::Output && v.ty == torsion_core::VarType::Real
                    })
                    .map(|(i, _)| i as u32)
                    .collect();
                let h = prepared.sample_time.unwrap_or(1e-3);
                Fmu { prepared, dir, outputs, h }
            })
            .collect()
    })
}

fn library() -> &'static PathBuf {
    static L: OnceLock<PathBuf> = OnceLock::new();
    L.get_or_init(|| torsion_fmi::binary::locate(None).unwrap_or_else(|e| panic!("the FMU binary: {e}")))
}

struct Model<'a> {
    fmi: u32,
    fmu: &'a Fmu,
    inst: Option<(Instance, St)>,
    slots: Vec<Slot>,
}

/// The expected status and values of one call, and the concrete call.
struct Expect {
    call: Call,
    ok: bool,
    values: Vec<u64>,
}

impl<'a> Model<'a> {
    fn new(fmi: u32, fmu: &'a Fmu) -> Self {
        Model { fmi, fmu, inst: None, slots: vec![Slot::Empty; SLOTS] }
    }

    fn drop_instance(&mut self) {
        self.inst = None;
        for s in &mut self.slots {
            if matches!(s, Slot::Saved(..)) {
                *s = Slot::Dangling;
            }
        }
    }

    /// Apply `call` (setting a `DoStep`'s time); returns it with its expected outcome.
    fn apply(&mut self, mut call: Call) -> Expect {
        let cfg = &self.fmu.prepared.cfg;
        match call {
            Call::Instantiate { good_token, null_name } => {
                self.drop_instance();
                let ok = good_token && !null_name;
                if ok {
                    let inst = cfg.instance("fuzz", Some(&self.fmu.dir)).unwrap();
                    self.inst = Some((inst, St::Instantiated));
                }
                return Expect { call, ok, values: vec![] };
            }
            Call::Free => {
                self.drop_instance();
                return Expect { call, ok: true, values: vec![] };
            }
            _ => {}
        }
        let now = self.inst.as_ref().map_or(0.0, |(i, _)| i.time());
        if let Call::DoStep { ref mut t, .. } = call {
            *t = now.to_bits();
        }
        let Some((inst, st)) = self.inst.as_mut().filter(|_| !matches!(call, Call::DoStepForeign)) else {
            return Expect { call, ok: false, values: vec![] };
        };
        use St::*;
        let allowed = match call {
            Call::EnterInit { .. } => *st == Instantiated,
            Call::ExitInit => *st == Init,
            Call::SetReal { .. } => matches!(*st, Instantiated | Init | Step),
            Call::GetReal { .. } | Call::GetNull | Call::GetOutputs => matches!(*st, Init | Step | Terminated | Error),
            Call::DoStep { .. } | Call::Terminate => *st == Step,
            _ => true,
        };
        let f = f64::from_bits;
        // FMI 3.0 declares the independent variable `time` after the block's variables (read-only)
        let time_vr = (self.fmi == 3).then_some(self.fmu.prepared.spec.vars.len() as u32);
        let mut values = Vec::new();
        let ok = allowed
            && match call {
                Call::EnterInit { start } => f(start).is_finite() && inst.enter_initialization(f(start)).is_ok(),
                Call::ExitInit => inst.exit_initialization().is_ok(),
                Call::SetReal { vr, .. } if Some(vr) == time_vr => false,
                Call::SetReal { vr, value } => inst.set_real(&[vr as ValueRef], &[f(value)]).is_ok(),
                Call::GetReal { vr } if Some(vr) == time_vr => {
                    values = vec![now.to_bits()];
                    true
                }
                Call::GetReal { vr } => {
                    let mut x = [0.0];
                    let r = inst.get_real(&[vr as ValueRef], &mut x).is_ok();
                    values = vec![x[0].to_bits()];
                    r
                }
                Call::GetOutputs => {
                    let mut x = vec![0.0; self.fmu.outputs.len()];
                    let r = inst.get_real(&self.fmu.outputs, &mut x).is_ok();
                    values = x.iter().map(|v| v.to_bits()).collect();
                    r
                }
                Call::GetNull | Call::SetForeignState | Call::Unsupported => false,
                Call::DoStep { late, h, .. } => {
                    let h = h.size(self.fmu.h);
                    !late && h.is_finite() && h > 0.0 && inst.do_step(now, h).is_ok()
                }
                Call::Terminate => inst.terminate().is_ok(),
                Call::Reset => {
                    inst.reset();
                    *st = Instantiated;
                    cfg.apply_values(inst).is_ok()
                }
                Call::GetState { slot } => match self.slots[slot] {
                    Slot::Dangling => false,
                    _ => {
                        self.slots[slot] = Slot::Saved(*st, inst.snapshot().unwrap());
                        true
                    }
                },
                Call::SetState { slot } => match &self.slots[slot] {
                    Slot::Saved(s, snap) => {
                        let r = inst.restore(snap).is_ok();
                        *st = *s;
                        r
                    }
                    _ => false,
                },
                Call::FreeState { slot } => match self.slots[slot] {
                    Slot::Dangling => false,
                    _ => {
                        self.slots[slot] = Slot::Empty;
                        true
                    }
                },
                Call::Deserialize { from, to, damage } => match (&self.slots[from], &self.slots[to]) {
                    (Slot::Saved(..), Slot::Empty | Slot::Saved(..)) if matches!(damage, Damage::None) => {
                        self.slots[to] = self.slots[from].clone();
                        true
                    }
                    _ => false,
                },
                Call::Instantiate { .. } | Call::Free | Call::DoStepForeign => unreachable!(),
            };
        if ok {
            match call {
                Call::EnterInit { .. } => *st = Init,
                Call::ExitInit => *st = Step,
                Call::Terminate => *st = Terminated,
                _ => {}
            }
        } else {
            *st = Error;
            values.clear();
        }
        Expect { call, ok, values }
    }
}

/// A real value (as bits): mostly finite, sometimes NaN, ±inf or 1e300.
fn val() -> impl Strategy<Value = u64> {
    prop_oneof![
        8 => -3.0..3.0f64,
        3 => 0.0..0.01f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
    ]
    .prop_map(f64::to_bits)
}

fn call() -> impl Strategy<Value = Call> {
    let slot = 0..SLOTS;
    prop_oneof![
        1 => (prop::bool::weighted(0.9), prop::bool::weighted(0.1))
            .prop_map(|(good_token, null_name)| Call::Instantiate { good_token, null_name }),
        1 => Just(Call::Free),
        3 => prop_oneof![6 => Just(0.0f64.to_bits()), 1 => val()].prop_map(|start| Call::EnterInit { start }),
        3 => Just(Call::ExitInit),
        6 => (0..24u32, val()).prop_map(|(vr, value)| Call::SetReal { vr, value }),
        5 => (0..24u32).prop_map(|vr| Call::GetReal { vr }),
        1 => Just(Call::GetNull),
        4 => Just(Call::GetOutputs),
        8 => (prop::bool::weighted(0.1), prop_oneof![
                12 => Just(Step::Nominal), 1 => Just(Step::Half), 1 => Just(Step::Zero),
                1 => Just(Step::Negative), 1 => Just(Step::NaN), 1 => Just(Step::Inf)])
            .prop_map(|(late, h)| Call::DoStep { late, t: 0, h }),
        1 => Just(Call::DoStepForeign),
        1 => Just(Call::Terminate),
        2 => Just(Call::Reset),
        2 => slot.clone().prop_map(|slot| Call::GetState { slot }),
        2 => slot.clone().prop_map(|slot| Call::SetState { slot }),
        1 => Just(Call::SetForeignState),
        1 => slot.clone().prop_map(|slot| Call::FreeState { slot }),
        2 => (slot.clone(), slot, prop_oneof![
                3 => Just(Damage::None),
                1 => (any::<usize>(), any::<u8>()).prop_map(|(at, mask)| Damage::Flip { at, mask }),
                1 => any::<usize>().prop_map(|keep| Damage::Cut { keep })])
            .prop_map(|(from, to, damage)| Call::Deserialize { from, to, damage }),
        1 => Just(Call::Unsupported),
    ]
}

/// Reset and initialize again (most calls after an error fail until then).
fn recover() -> Vec<Call> {
    vec![Call::Reset, Call::EnterInit { start: 0.0f64.to_bits() }, Call::ExitInit]
}

/// A few nominal steps, each followed by reading every output.
fn steps(n: usize) -> Vec<Call> {
    (0..n).flat_map(|_| [Call::DoStep { late: false, t: 0, h: Step::Nominal }, Call::GetOutputs]).collect()
}

/// A sequence: the kind, whether it starts with a clean instantiate + initialization, the calls
/// (single random calls mixed with recoveries and runs of legal steps).
fn sequence() -> impl Strategy<Value = (usize, bool, Vec<Call>)> {
    let chunk = prop_oneof![
        8 => call().prop_map(|c| vec![c]),
        2 => Just(recover()),
        3 => (1..6usize).prop_map(steps),
    ];
    let calls = prop::collection::vec(chunk, 1..24).prop_map(|v| v.concat());
    (0..KINDS.len(), prop::bool::weighted(0.8), calls)
}

fn run_child(job: &Job, tag: &str) -> Outcome {
    let path = scratch().join(format!("{tag}_{}.json", std::process::id()));
    std::fs::write(&path, serde_json::to_vec(job).unwrap()).unwrap();
    let out_path = path.with_extension("out.json");
    let _ = std::fs::remove_file(&out_path);
    let o = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "fuzz_child_entry", "--nocapture", "--test-threads=1"])
        .env(JOB_ENV, &path)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "the child process died ({}) on the calls {:?}\n--- stderr\n{}",
        o.status,
        job.calls,
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&std::fs::read(&out_path).unwrap()).unwrap()
}

fn job(fmi: u32, fmu: &Fmu, calls: Vec<Call>, cycles: usize) -> Job {
    let dir = fmu.dir.display().to_string();
    Job {
        fmi,
        lib: library().clone(),
        resources: if fmi == 2 { format!("file://{dir}") } else { format!("{dir}/") },
        token: fmu.prepared.cfg.guid.clone(),
        calls,
        outputs: fmu.outputs.clone(),
        h: fmu.h,
        cycles,
    }
}

/// Counts over the sequences of one test (to show that the legal paths are exercised).
#[derive(Default)]
struct Stats {
    calls: Cell<usize>,
    legal: Cell<usize>,
    steps: Cell<usize>,
    values: Cell<usize>,
}

fn check_sequence(
    fmi: u32,
    kind: usize,
    clean_start: bool,
    calls: &[Call],
    stats: &Stats,
) -> Result<(), TestCaseError> {
    let fmu = &fmus()[kind];
    let mut all: Vec<Call> = Vec::new();
    if clean_start {
        all.push(Call::Instantiate { good_token: true, null_name: false });
        all.push(Call::EnterInit { start: 0.0f64.to_bits() });
        all.push(Call::ExitInit);
    }
    all.extend_from_slice(calls);
    let mut model = Model::new(fmi, fmu);
    let expect: Vec<Expect> = all.into_iter().map(|c| model.apply(c)).collect();
    let out = run_child(&job(fmi, fmu, expect.iter().map(|e| e.call.clone()).collect(), 0), &format!("fmi{fmi}"));
    prop_assert_eq!(out.status.len(), expect.len());
    for (i, (e, (&s, v))) in expect.iter().zip(out.status.iter().zip(&out.values)).enumerate() {
        let trace = || {
            let calls: Vec<&Call> = expect.iter().map(|e| &e.call).collect();
            format!("FMI {fmi}, {}: call {i} {:?} of {calls:?}", KINDS[kind], e.call)
        };
        prop_assert_eq!(s, if e.ok { 0 } else { ERR }, "status: {}", trace());
        prop_assert_eq!(v, &e.values, "values (bits) differ from the native block: {}", trace());
        stats.calls.set(stats.calls.get() + 1);
        stats.legal.set(stats.legal.get() + e.ok as usize);
        stats.steps.set(stats.steps.get() + (e.ok && matches!(e.call, Call::DoStep { .. })) as usize);
        stats.values.set(stats.values.get() + v.len());
    }
    Ok(())
}

fn config() -> ProptestConfig {
    let cases = std::env::var("TORSION_FMI_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(24);
    ProptestConfig { cases, failure_persistence: None, ..ProptestConfig::default() }
}

fn fuzz(fmi: u32) {
    let stats = Stats::default();
    let mut runner = TestRunner::new(config());
    let t0 = std::time::Instant::now();
    let r = runner.run(&sequence(), |(kind, clean, calls)| check_sequence(fmi, kind, clean, &calls, &stats));
    if let Err(e) = r {
        panic!("FMI {fmi}: {e}");
    }
    let (n, legal, steps, values) = (stats.calls.get(), stats.legal.get(), stats.steps.get(), stats.values.get());
    eprintln!(
        "FMI {fmi}: {} sequences, {n} calls ({legal} legal, {} refused with Error), {steps} steps, \
         {values} values equal to the native block, {:.1} s",
        config().cases,
        n - legal,
        t0.elapsed().as_secs_f64()
    );
    assert!(legal > 0 && n > legal && steps > 0 && values > 0, "the sequences exercise legal and illegal calls");
}

#[test]
fn random_fmi2_call_sequences_never_crash_and_match_the_model() {
    fuzz(2);
}

#[test]
fn random_fmi3_call_sequences_never_crash_and_match_the_model() {
    fuzz(3);
}

/// 1000 cycles of instantiate, initialize, get an FMU state (never freed), step, free:
/// the child's resident memory grows by less than 2 MB after 50 warm-up cycles.
#[test]
fn a_thousand_instantiate_free_cycles_do_not_leak() {
    for fmi in [2, 3] {
        let fmu = &fmus()[1]; // TwoMass
        let out = run_child(&job(fmi, fmu, vec![], 1000), &format!("cycles{fmi}"));
        let (a, b) = (out.rss_kb[0], out.rss_kb[1]);
        eprintln!("FMI {fmi}: resident memory after 50 cycles {a} kB, after 1050 cycles {b} kB");
        assert!(b < a + 2048, "FMI {fmi}: resident memory grew from {a} kB to {b} kB over 1000 cycles");
    }
}
