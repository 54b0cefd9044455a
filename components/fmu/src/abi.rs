//! The only `unsafe` code of torsion-fmu: the FMI 2.0 and FMI 3.0 C ABI.
//!
//! - [`Library::load`] opens the binary with libloading and resolves **every**
//!   function the importer will call before anything else is done; a missing
//!   one is an error naming it. The function pointers are copied out of the
//!   library and stay valid because [`Library`] keeps the library open and every
//!   [`RawInstance`] holds an `Arc<Library>`.
//! - [`RawInstance`] owns one instance handle (never NULL: a NULL from
//!   instantiate is an error) and its callback data (boxed, at a fixed address
//!   for the instance's whole life, as FMI 2.0 requires for
//!   `fmi2CallbackFunctions`). Its methods take `&mut self`, so one instance is
//!   never called concurrently; every slice handed to C is checked for length
//!   first; the instance is freed on drop (not after a `Fatal` status, after
//!   which the standards allow no further call).
//! - The logger callbacks (FMI 2.0 through the C shim `c/logger.c`, which does
//!   the printf formatting; FMI 3.0 directly) catch panics and never unwind into C.
//!
//! Status handling is left to the caller: every call returns `Result<_, Failure>`
//! with the function name and the status (`Discard`, `Error`, `Fatal`, `Pending`).
#![allow(unsafe_code)] // an FMI C ABI module: each unsafe block carries a `// SAFETY:` comment

use crate::model::{FmiVersion, ValueKind};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::NonNull;
use std::sync::{Arc, Mutex};
use torsion_core::log::{Level, LogRecord, LogSink};

/// Status of an FMI call (the vocabulary's `fmi2Status` / `fmi3Status`).
pub use torsion_fmi_schema::Status;

/// A failed call: the function and what it returned.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// The FMI function (or `set` / `get` for a call refused before reaching the FMU).
    pub function: &'static str,
    /// What happened (`returned Error`, `returned NULL`, `not called: ...`).
    pub outcome: String,
    /// The instance returned `Fatal` (now or earlier): it is not called again, not even freed.
    pub fatal: bool,
}

static CALL_OBSERVER: std::sync::OnceLock<fn(&'static str)> = std::sync::OnceLock::new();

/// Have `f` called with the name of every FMI function (or `set` / `get` for the
/// typed setters and getters) just before the importer calls it, process-wide
/// and once for the process's life: an FMU host (`crate::isolate`) records where
/// the FMU was when it crashed. Returns `false` if an observer was set before.
pub fn set_call_observer(f: fn(&'static str)) -> bool {
    CALL_OBSERVER.set(f).is_ok()
}

/// Run `f` on a zeroed scratch buffer of `n` elements: on the stack for up to
/// 32 (the usual case: no allocation per call), else on the heap.
#[inline]
fn with_buf<T: Default + Copy, R>(n: usize, f: impl FnOnce(&mut [T]) -> R) -> R {
    if n <= 8 {
        let mut a = [T::default(); 8];
        f(&mut a[..n])
    } else if n <= 32 {
        let mut a = [T::default(); 32];
        f(&mut a[..n])
    } else {
        let mut v = vec![T::default(); n];
        f(&mut v)
    }
}

/// Refuse integer values that are not whole or outside the C type of `kind` (module `crate::exact`).
fn check_ints(kind: ValueKind, vrs: &[Vr], vals: &[f64]) -> Result<(), Failure> {
    let Some((lo, hi)) = crate::exact::kind_range(kind) else {
        return Ok(());
    };
    for (k, &x) in vals.iter().enumerate() {
        let i = x as i128;
        if !(i as f64 == x && (lo..=hi).contains(&i)) {
            let at = if vrs.len() == vals.len() {
                format!("valueReference {}", vrs[k])
            } else {
                format!("value {k} of valueReferences {vrs:?}")
            };
            return Err(Failure {
                function: "set",
                outcome: format!(
                    "not called: {x} for {at} is not an {} value (a whole number in [{lo}, {hi}])",
                    crate::exact::type_name(kind)
                ),
                fatal: false,
            });
        }
    }
    Ok(())
}

/// `fmi2OK` / `fmi3OK`: the status of a call that needs no further look.
const STATUS_OK: c_int = 0;

pub(crate) fn check(function: &'static str, s: c_int) -> Result<(), Failure> {
    match Status::from_c(s) {
        Status::Ok | Status::Warning => Ok(()),
        st => Err(Failure { function, outcome: format!("returned {st:?}"), fatal: st == Status::Fatal }),
    }
}

// Every function pointer has the type of its typedef in fmi2FunctionTypes.h / fmi3FunctionTypes.h
// (`torsion_fmi_schema::c`, checked against the official headers by that crate's tests/c_headers.rs).
use torsion_fmi_schema::c;

type Comp = *mut c_void;
type Vr = u32;
type Call = c::fmi2EnterInitializationModeTYPE;
type Free = c::fmi2FreeInstanceTYPE;
type GetState = c::fmi2GetFMUstateTYPE;
type SetState = c::fmi2SetFMUstateTYPE;
type StateSize = c::fmi2SerializedFMUstateSizeTYPE;
type Serialize = c::fmi2SerializeFMUstateTYPE;
type Deserialize = c::fmi2DeSerializeFMUstateTYPE;

extern "C" {
    fn torsion_fmu_logger2(
        env: *mut c_void,
        inst: *const c_char,
        status: c_int,
        cat: *const c_char,
        msg: *const c_char,
        ...
    );
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// `fmi2CallbackFunctions`.
type Callbacks2 = c::fmi2CallbackFunctions;

/// State functions (present only when the FMU declares it can get and set its state).
#[derive(Clone, Copy)]
struct StateFns {
    get: GetState,
    set: SetState,
    free: GetState,
    /// Present only when the FMU declares it can serialize its state.
    ser: Option<(StateSize, Serialize, Deserialize)>,
}

#[derive(Clone, Copy)]
struct Fns2 {
    instantiate: c::fmi2InstantiateTYPE,
    free_instance: Free,
    setup_experiment: c::fmi2SetupExperimentTYPE,
    enter_init: Call,
    exit_init: Call,
    terminate: Call,
    reset: Call,
    get_real: c::fmi2GetRealTYPE,
    set_real: c::fmi2SetRealTYPE,
    get_integer: c::fmi2GetIntegerTYPE,
    set_integer: c::fmi2SetIntegerTYPE,
    get_boolean: c::fmi2GetBooleanTYPE,
    set_boolean: c::fmi2SetBooleanTYPE,
    /// `None` in a Model Exchange load of a binary without it.
    do_step: Option<c::fmi2DoStepTYPE>,
    /// Asked after a `Discard` of `fmi2DoStep` (optional: an FMU without them never ends the run).
    get_boolean_status: Option<c::fmi2GetBooleanStatusTYPE>,
    get_real_status: Option<c::fmi2GetRealStatusTYPE>,
}

#[derive(Clone, Copy)]
struct Fns3 {
    /// `None` in a Model Exchange load of a binary without it.
    instantiate: Option<c::fmi3InstantiateCoSimulationTYPE>,
    free_instance: c::fmi3FreeInstanceTYPE,
    enter_init: c::fmi3EnterInitializationModeTYPE,
    exit_init: c::fmi3ExitInitializationModeTYPE,
    terminate: c::fmi3TerminateTYPE,
    reset: c::fmi3ResetTYPE,
    /// `None` in a Model Exchange load of a binary without it.
    do_step: Option<c::fmi3DoStepTYPE>,
    f64: (c::fmi3GetFloat64TYPE, c::fmi3SetFloat64TYPE),
    f32: (c::fmi3GetFloat32TYPE, c::fmi3SetFloat32TYPE),
    i8: (c::fmi3GetInt8TYPE, c::fmi3SetInt8TYPE),
    u8: (c::fmi3GetUInt8TYPE, c::fmi3SetUInt8TYPE),
    i16: (c::fmi3GetInt16TYPE, c::fmi3SetInt16TYPE),
    u16: (c::fmi3GetUInt16TYPE, c::fmi3SetUInt16TYPE),
    i32: (c::fmi3GetInt32TYPE, c::fmi3SetInt32TYPE),
    u32: (c::fmi3GetUInt32TYPE, c::fmi3SetUInt32TYPE),
    i64: (c::fmi3GetInt64TYPE, c::fmi3SetInt64TYPE),
    u64: (c::fmi3GetUInt64TYPE, c::fmi3SetUInt64TYPE),
    /// `fmi3Boolean` is read and written as its byte (see `torsion_fmi_schema::c::fmi3Boolean`).
    boolean: (c::fmi3GetBooleanTYPE, c::fmi3SetBooleanTYPE),
}

#[derive(Clone, Copy)]
enum Fns {
    V2(Fns2),
    V3(Fns3),
}

/// A loaded FMU binary with every function the importer calls resolved.
pub struct Library {
    fns: Fns,
    state: Option<StateFns>,
    /// The Model Exchange functions ([`Library::load_model_exchange`]), else `None`.
    pub(crate) me: Option<crate::me::abi::MeFns>,
    /// Kept open for as long as any function pointer above may be called.
    _lib: libloading::Library,
}

/// What [`Library::load`] needs to know about the FMU.
pub struct LoadSpec<'a> {
    /// The function set to resolve.
    pub version: FmiVersion,
    /// Also resolve get, set and free FMU state.
    pub can_get_and_set_state: bool,
    /// Also resolve the serialization functions (with `can_get_and_set_state`).
    pub can_serialize_state: bool,
    /// The binary (unpacked).
    pub path: &'a std::path::Path,
}

/// Why [`Library::load`] failed.
pub enum LoadError {
    /// The library cannot be opened: the loader's message.
    Open(String),
    /// A needed function is not exported.
    Missing {
        /// The function.
        symbol: String,
        /// Why it is needed beyond the base set (the capability that asks for it), or empty.
        why: &'static str,
    },
    /// `GetVersion` or `fmi2GetTypesPlatform` returns an unexpected text: which, and what.
    Mismatch(String),
}

impl Library {
    /// Open the binary and resolve every function of Co-Simulation (see the module doc).
    pub fn load(spec: &LoadSpec) -> Result<Library, LoadError> {
        Self::load_as(spec, false)
    }

    /// Open the binary and resolve every function of Model Exchange (`crate::me`); instances
    /// are made with `fmi2Instantiate(fmi2ModelExchange)` / `fmi3InstantiateModelExchange`.
    pub fn load_model_exchange(spec: &LoadSpec) -> Result<Library, LoadError> {
        Self::load_as(spec, true)
    }

    fn load_as(spec: &LoadSpec, model_exchange: bool) -> Result<Library, LoadError> {
        // SAFETY: loading a shared library runs its initializers; an FMU binary is
        // trusted code by the nature of FMI (the importer runs it).
        let lib = unsafe { libloading::Library::new(spec.path) }.map_err(|e| LoadError::Open(e.to_string()))?;
        macro_rules! sym {
            ($name:literal, $why:expr) => {{
                // SAFETY: the symbol is declared by the FMI standard with exactly this
                // signature (the field's type); the pointer is used only while `lib` lives.
                match unsafe { lib.get(concat!($name, "\0").as_bytes()) } {
                    Ok(f) => *f,
                    Err(_) => return Err(LoadError::Missing { symbol: $name.to_string(), why: $why }),
                }
            }};
            ($name:literal) => {
                sym!($name, "")
            };
        }
        macro_rules! optional_sym {
            ($name:literal) => {{
                // SAFETY: as in `sym!`.
                unsafe { lib.get(concat!($name, "\0").as_bytes()) }.ok().map(|f| *f)
            }};
        }
        // A Co-Simulation function: optional in a Model Exchange load.
        macro_rules! cs_sym {
            ($name:literal) => {
                if model_exchange {
                    // SAFETY: as in `sym!`.
                    unsafe { lib.get(concat!($name, "\0").as_bytes()) }.ok().map(|f| *f)
                } else {
                    Some(sym!($name))
                }
            };
        }
        const ST: &str = " (the FMU declares it can get and set its state)";
        const SER: &str = " (the FMU declares it can serialize its state)";
        let (fns, state) = match spec.version {
            FmiVersion::Fmi2 => {
                let version: unsafe extern "C" fn() -> *const c_char = sym!("fmi2GetVersion");
                let platform: unsafe extern "C" fn() -> *const c_char = sym!("fmi2GetTypesPlatform");
                // SAFETY: both return a static NUL-terminated string (or NULL, checked).
                let (v, p) = unsafe { (text(version()), text(platform())) };
                if !v.starts_with("2.") {
                    return Err(LoadError::Mismatch(format!("fmi2GetVersion() returns \"{v}\", not 2.x")));
                }
                if p != "default" {
                    return Err(LoadError::Mismatch(format!(
                        "fmi2GetTypesPlatform() returns \"{p}\", not \"default\""
                    )));
                }
                let f = Fns2 {
                    instantiate: sym!("fmi2Instantiate"),
                    free_instance: sym!("fmi2FreeInstance"),
                    setup_experiment: sym!("fmi2SetupExperiment"),
                    enter_init: sym!("fmi2EnterInitializationMode"),
                    exit_init: sym!("fmi2ExitInitializationMode"),
                    terminate: sym!("fmi2Terminate"),
                    reset: sym!("fmi2Reset"),
                    get_real: sym!("fmi2GetReal"),
                    set_real: sym!("fmi2SetReal"),
                    get_integer: sym!("fmi2GetInteger"),
                    set_integer: sym!("fmi2SetInteger"),
                    get_boolean: sym!("fmi2GetBoolean"),
                    set_boolean: sym!("fmi2SetBoolean"),
                    do_step: cs_sym!("fmi2DoStep"),
                    get_boolean_status: optional_sym!("fmi2GetBooleanStatus"),
                    get_real_status: optional_sym!("fmi2GetRealStatus"),
                };
                let state = if spec.can_get_and_set_state {
                    Some(StateFns {
                        get: sym!("fmi2GetFMUstate", ST),
                        set: sym!("fmi2SetFMUstate", ST),
                        free: sym!("fmi2FreeFMUstate", ST),
                        ser: if spec.can_serialize_state {
                            Some((
                                sym!("fmi2SerializedFMUstateSize", SER),
                                sym!("fmi2SerializeFMUstate", SER),
                                sym!("fmi2DeSerializeFMUstate", SER),
                            ))
                        } else {
                            None
                        },
                    })
                } else {
                    None
                };
                (Fns::V2(f), state)
            }
            FmiVersion::Fmi3 => {
                let version: unsafe extern "C" fn() -> *const c_char = sym!("fmi3GetVersion");
                // SAFETY: returns a static NUL-terminated string (or NULL, checked).
                let v = unsafe { text(version()) };
                if !v.starts_with("3.") {
                    return Err(LoadError::Mismatch(format!("fmi3GetVersion() returns \"{v}\", not 3.x")));
                }
                let f = Fns3 {
                    instantiate: cs_sym!("fmi3InstantiateCoSimulation"),
                    free_instance: sym!("fmi3FreeInstance"),
                    enter_init: sym!("fmi3EnterInitializationMode"),
                    exit_init: sym!("fmi3ExitInitializationMode"),
                    terminate: sym!("fmi3Terminate"),
                    reset: sym!("fmi3Reset"),
                    do_step: cs_sym!("fmi3DoStep"),
                    f64: (sym!("fmi3GetFloat64"), sym!("fmi3SetFloat64")),
                    f32: (sym!("fmi3GetFloat32"), sym!("fmi3SetFloat32")),
                    i8: (sym!("fmi3GetInt8"), sym!("fmi3SetInt8")),
                    u8: (sym!("fmi3GetUInt8"), sym!("fmi3SetUInt8")),
                    i16: (sym!("fmi3GetInt16"), sym!("fmi3SetInt16")),
                    u16: (sym!("fmi3GetUInt16"), sym!("fmi3SetUInt16")),
                    i32: (sym!("fmi3GetInt32"), sym!("fmi3SetInt32")),
                    u32: (sym!("fmi3GetUInt32"), sym!("fmi3SetUInt32")),
                    i64: (sym!("fmi3GetInt64"), sym!("fmi3SetInt64")),
                    u64: (sym!("fmi3GetUInt64"), sym!("fmi3SetUInt64")),
                    boolean: (sym!("fmi3GetBoolean"), sym!("fmi3SetBoolean")),
                };
                let state = if spec.can_get_and_set_state {
                    Some(StateFns {
                        get: sym!("fmi3GetFMUState", ST),
                        set: sym!("fmi3SetFMUState", ST),
                        free: sym!("fmi3FreeFMUState", ST),
                        ser: if spec.can_serialize_state {
                            Some((
                                sym!("fmi3SerializedFMUStateSize", SER),
                                sym!("fmi3SerializeFMUState", SER),
                                sym!("fmi3DeserializeFMUState", SER),
                            ))
                        } else {
                            None
                        },
                    })
                } else {
                    None
                };
                (Fns::V3(f), state)
            }
        };
        let me = if model_exchange { Some(crate::me::abi::MeFns::resolve(&lib, spec.version)?) } else { None };
        Ok(Library { fns, state, me, _lib: lib })
    }
}

/// # Safety
/// `p` is NULL or a NUL-terminated string.
unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// Per-instance logger target (the FMI instance environment).
pub struct LogEnv {
    /// The instance name the records carry.
    pub instance: String,
    /// Where the records go.
    pub sink: Arc<dyn LogSink>,
    /// The last message logged, as `category: text`.
    pub last: Mutex<String>,
}

/// Characters of an FMU's log message (and of its category) torsion keeps: the rest is cut
/// with a note, in the log, in error messages, study error cells and summaries alike.
pub const MAX_LOG_MESSAGE_CHARS: usize = 1000;

impl LogEnv {
    fn record(&self, status: c_int, category: String, message: String) {
        let category = torsion_core::clip_text(&category, torsion_core::MAX_ECHO_CHARS);
        let message = torsion_core::clip_text(&message, MAX_LOG_MESSAGE_CHARS);
        let level = match Status::from_c(status) {
            Status::Ok | Status::Pending => Level::Info,
            Status::Warning => Level::Warning,
            _ => Level::Error,
        };
        *self.last.lock().unwrap_or_else(|p| p.into_inner()) = format!("{category}: {message}");
        self.sink.record(LogRecord { instance: self.instance.clone(), category, level, message });
    }
    /// The last message, or `(none)`.
    pub fn last_message(&self) -> String {
        let s = self.last.lock().unwrap_or_else(|p| p.into_inner()).clone();
        if s.is_empty() {
            "(none)".into()
        } else {
            s
        }
    }
}

/// Called by `c/logger.c` with the formatted message.
///
/// # Safety
/// `env` is NULL or the `LogEnv` passed at instantiation (alive while its
/// instance is); the strings are NULL or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn torsion_fmu_log_text(
    env: *mut c_void,
    _instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if let Some(env) = (env as *const LogEnv).as_ref() {
            env.record(status, text(category), text(message));
        }
    }));
}

/// `fmi3LogMessageCallback`.
///
/// # Safety
/// As [`torsion_fmu_log_text`].
unsafe extern "C" fn log3(env: *mut c_void, status: c_int, category: *const c_char, message: *const c_char) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if let Some(env) = (env as *const LogEnv).as_ref() {
            env.record(status, text(category), text(message));
        }
    }));
}

/// Everything `instantiate` needs.
pub struct InstantiateArgs<'a> {
    /// `instanceName`.
    pub name: &'a str,
    /// FMI 2 `fmuGUID`, FMI 3 `instantiationToken`.
    pub token: &'a str,
    /// FMI 2: the `file:` URI of `resources`; FMI 3: its path with a trailing separator.
    pub resources: &'a str,
    /// `loggingOn`.
    pub logging_on: bool,
    /// The instance environment the logger callbacks receive; owned by the instance.
    pub env: Box<LogEnv>,
}

/// An opaque FMU state owned by an instance (freed with it).
pub struct FmuState(NonNull<c_void>);

/// A heap value whose address was handed to the FMU: allocated by a `Box` and never
/// moved as one again (moving a `Box` asserts unique access and would invalidate the
/// pointer the FMU keeps), freed on drop. Rust reads it through shared references only.
struct Pinned<T>(NonNull<T>);

impl<T> Pinned<T> {
    fn new(b: Box<T>) -> Self {
        Pinned(NonNull::from(Box::leak(b)))
    }
    fn as_ptr(&self) -> *mut T {
        self.0.as_ptr()
    }
    fn get(&self) -> &T {
        // SAFETY: the pointer came from `Box::leak` and stays valid until `drop`; only
        // shared references are made from it (the FMU's callbacks take `&T` too).
        unsafe { self.0.as_ref() }
    }
    fn into_box(self) -> Box<T> {
        let p = self.0;
        std::mem::forget(self);
        // SAFETY: `p` came from `Box::leak` and `self` is forgotten, so it is freed once.
        unsafe { Box::from_raw(p.as_ptr()) }
    }
}

impl<T> Drop for Pinned<T> {
    fn drop(&mut self) {
        // SAFETY: the pointer came from `Box::leak` and is freed only here.
        drop(unsafe { Box::from_raw(self.0.as_ptr()) });
    }
}

/// One live FMU instance (see the module doc).
pub struct RawInstance {
    pub(crate) lib: Arc<Library>,
    comp: NonNull<c_void>,
    env: Pinned<LogEnv>,
    _callbacks: Option<Pinned<Callbacks2>>,
    _strings: [CString; 3],
    states: Vec<FmuState>,
    fatal: bool,
}

// SAFETY: both standards allow the functions of one instance to be called from
// any thread as long as calls do not overlap; `&mut self` on every call
// guarantees that. `RawInstance` is not `Sync`. Calls into FMI 2.0 binaries are
// additionally serialized per FMU by the caller (crate::block).
unsafe impl Send for RawInstance {}

fn not_exported(function: &'static str) -> Failure {
    Failure {
        function,
        outcome: "not called: the binary does not export it (a Model Exchange load)".into(),
        fatal: false,
    }
}

fn cstring(s: &str, what: &'static str) -> Result<CString, Failure> {
    CString::new(s).map_err(|_| Failure {
        function: what,
        outcome: "cannot be called: a text argument contains NUL".into(),
        fatal: false,
    })
}

impl RawInstance {
    /// Instantiate (FMI 2: `fmi2Instantiate` as Co-Simulation; FMI 3:
    /// `fmi3InstantiateCoSimulation` without event mode or early return). A
    /// NULL result is a [`Failure`]; the log environment is returned with it.
    pub fn instantiate(lib: &Arc<Library>, a: InstantiateArgs) -> Result<RawInstance, (Failure, Box<LogEnv>)> {
        let InstantiateArgs { name, token, resources, logging_on, env } = a;
        let me = lib.me.as_ref();
        let fname = match (lib.fns, me) {
            (Fns::V2(_), _) => "fmi2Instantiate",
            (Fns::V3(_), None) => "fmi3InstantiateCoSimulation",
            (Fns::V3(_), Some(_)) => "fmi3InstantiateModelExchange",
        };
        let strings = match (cstring(name, fname), cstring(token, fname), cstring(resources, fname)) {
            (Ok(a), Ok(b), Ok(c)) => [a, b, c],
            (Err(e), _, _) | (_, Err(e), _) | (_, _, Err(e)) => return Err((e, env)),
        };
        let env = Pinned::new(env);
        let env_ptr = env.as_ptr() as *mut c_void;
        let (comp, callbacks) = match lib.fns {
            Fns::V2(f) => {
                let cb = Pinned::new(Box::new(Callbacks2 {
                    logger: Some(torsion_fmu_logger2),
                    allocateMemory: Some(calloc),
                    freeMemory: Some(free),
                    stepFinished: None,
                    componentEnvironment: env_ptr,
                }));
                let kind = if me.is_some() { c::fmi2ModelExchange } else { c::fmi2CoSimulation };
                // SAFETY: the strings are NUL-terminated and outlive the instance; the
                // callback struct is boxed and kept for the instance's life.
                let c = unsafe {
                    (f.instantiate)(
                        strings[0].as_ptr(),
                        kind,
                        strings[1].as_ptr(),
                        strings[2].as_ptr(),
                        cb.as_ptr(),
                        0,
                        logging_on as c_int,
                    )
                };
                (c, Some(cb))
            }
            Fns::V3(_) if me.is_some() => {
                let inst = me.and_then(crate::me::abi::MeFns::instantiate3);
                let c = match inst {
                    // SAFETY: as above (not visible, the logger with its environment).
                    Some(inst) => unsafe {
                        inst(
                            strings[0].as_ptr(),
                            strings[1].as_ptr(),
                            strings[2].as_ptr(),
                            0,
                            logging_on as u8,
                            env_ptr,
                            Some(log3),
                        )
                    },
                    None => std::ptr::null_mut(),
                };
                (c, None)
            }
            Fns::V3(f) => {
                let Some(instantiate) = f.instantiate else {
                    let e = Failure { function: fname, outcome: "is not exported by the binary".into(), fatal: false };
                    return Err((e, env.into_box()));
                };
                // SAFETY: as above; no intermediate variables, no intermediate-update callback.
                let c = unsafe {
                    (instantiate)(
                        strings[0].as_ptr(),
                        strings[1].as_ptr(),
                        strings[2].as_ptr(),
                        0,
                        logging_on as u8,
                        0,
                        0,
                        std::ptr::null(),
                        0,
                        env_ptr,
                        Some(log3),
                        None,
                    )
                };
                (c, None)
            }
        };
        match NonNull::new(comp) {
            Some(comp) => Ok(RawInstance {
                lib: lib.clone(),
                comp,
                env,
                _callbacks: callbacks,
                _strings: strings,
                states: Vec::new(),
                fatal: false,
            }),
            None => {
                drop(callbacks);
                Err((Failure { function: fname, outcome: "returned NULL".into(), fatal: false }, env.into_box()))
            }
        }
    }

    /// The instance's log environment (its last message).
    pub fn log(&self) -> &LogEnv {
        self.env.get()
    }

    pub(crate) fn c(&self) -> Comp {
        self.comp.as_ptr()
    }

    pub(crate) fn guard(&mut self, function: &'static str, r: Result<(), Failure>) -> Result<(), Failure> {
        if self.fatal {
            return Err(Failure {
                function,
                outcome: "not called: an earlier call returned Fatal".into(),
                fatal: true,
            });
        }
        if let Err(e) = &r {
            self.fatal |= e.fatal;
        }
        r
    }

    pub(crate) fn dead(&self, function: &'static str) -> Result<(), Failure> {
        if let Some(observe) = CALL_OBSERVER.get() {
            observe(function);
        }
        if self.fatal {
            Err(Failure { function, outcome: "not called: an earlier call returned Fatal".into(), fatal: true })
        } else {
            Ok(())
        }
    }

    /// FMI 2: `fmi2SetupExperiment` (tolerance not defined). FMI 3: nothing (the times go to `enter_init`).
    pub fn setup_experiment(&mut self, t0: f64, stop: Option<f64>) -> Result<(), Failure> {
        self.dead("fmi2SetupExperiment")?;
        if let Fns::V2(f) = self.lib.fns {
            // SAFETY: live instance handle.
            let s = unsafe { (f.setup_experiment)(self.c(), 0, 0.0, t0, stop.is_some() as c_int, stop.unwrap_or(0.0)) };
            let r = check("fmi2SetupExperiment", s);
            return self.guard("fmi2SetupExperiment", r);
        }
        Ok(())
    }

    /// Enter initialization mode (FMI 3: with start and stop time, tolerance not defined).
    pub fn enter_init(&mut self, t0: f64, stop: Option<f64>) -> Result<(), Failure> {
        self.dead("enter initialization mode")?;
        let (name, s) = match self.lib.fns {
            // SAFETY: live instance handle.
            Fns::V2(f) => ("fmi2EnterInitializationMode", unsafe { (f.enter_init)(self.c()) }),
            // SAFETY: live instance handle; the other arguments are plain values.
            Fns::V3(f) => ("fmi3EnterInitializationMode", unsafe {
                (f.enter_init)(self.c(), 0, 0.0, t0, stop.is_some() as u8, stop.unwrap_or(0.0))
            }),
        };
        let r = check(name, s);
        self.guard(name, r)
    }

    fn simple(&mut self, which: u8) -> Result<(), Failure> {
        let (name, call) = match (self.lib.fns, which) {
            (Fns::V2(f), 0) => ("fmi2ExitInitializationMode", f.exit_init),
            (Fns::V2(f), 1) => ("fmi2Terminate", f.terminate),
            (Fns::V2(f), _) => ("fmi2Reset", f.reset),
            (Fns::V3(f), 0) => ("fmi3ExitInitializationMode", f.exit_init),
            (Fns::V3(f), 1) => ("fmi3Terminate", f.terminate),
            (Fns::V3(f), _) => ("fmi3Reset", f.reset),
        };
        self.dead(name)?;
        // SAFETY: live instance handle.
        let r = check(name, unsafe { call(self.c()) });
        self.guard(name, r)
    }

    /// `ExitInitializationMode`.
    pub fn exit_init(&mut self) -> Result<(), Failure> {
        self.simple(0)
    }
    /// `Terminate`.
    pub fn terminate(&mut self) -> Result<(), Failure> {
        self.simple(1)
    }
    /// `Reset`.
    pub fn reset(&mut self) -> Result<(), Failure> {
        self.simple(2)
    }

    /// `doStep(t, h)`: `Ok(None)` for a completed step, `Ok(Some(t_reached))` when the FMU
    /// asks to end the simulation (FMI 2: `Discard` and `fmi2GetBooleanStatus(fmi2Terminated)`
    /// true, `t_reached` from `fmi2GetRealStatus(fmi2LastSuccessfulTime)` or `t + h`; FMI 3:
    /// `terminateSimulation`, `t_reached` = `lastSuccessfulTime` after an early return, else
    /// `t + h`). An early return without a termination request is a failure (not allowed).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Option<f64>, Failure> {
        match &self.lib.fns {
            Fns::V2(f) => {
                self.dead("fmi2DoStep")?;
                let do_step = f.do_step.ok_or_else(|| not_exported("fmi2DoStep"))?;
                // SAFETY: live instance handle.
                let s = unsafe { do_step(self.c(), t, h, 0) };
                if s == STATUS_OK {
                    return Ok(None);
                }
                if Status::from_c(s) == Status::Discard {
                    if let Some(t_end) = self.terminated2(f, t + h) {
                        return Ok(Some(t_end));
                    }
                }
                let r = check("fmi2DoStep", s);
                self.guard("fmi2DoStep", r).map(|()| None)
            }
            Fns::V3(f) => {
                self.dead("fmi3DoStep")?;
                let do_step = f.do_step.ok_or_else(|| not_exported("fmi3DoStep"))?;
                let (mut event, mut term, mut early, mut last) = (0u8, 0u8, 0u8, t);
                // SAFETY: live instance handle; the four out-pointers are valid locals (the flags are
                // bytes: a value other than 0 or 1 written by the FMU is read as "set").
                let s = unsafe { do_step(self.c(), t, h, 0, &mut event, &mut term, &mut early, &mut last) };
                let r = check("fmi3DoStep", s);
                let r = match r {
                    Ok(()) if term != 0 => {
                        let reached = if early != 0 && last.is_finite() { last } else { t + h };
                        return Ok(Some(reached));
                    }
                    Ok(()) if early != 0 => Err(Failure {
                        function: "fmi3DoStep",
                        outcome: format!("returned early at t = {last} (early return was not allowed)"),
                        fatal: false,
                    }),
                    r => r,
                };
                self.guard("fmi3DoStep", r).map(|()| None)
            }
        }
    }

    /// After a `Discard` of `fmi2DoStep`: the time reached if the FMU has terminated.
    fn terminated2(&self, f: &Fns2, fallback: f64) -> Option<f64> {
        let get = f.get_boolean_status?;
        let mut done: c_int = 0;
        self.dead("fmi2GetBooleanStatus").ok()?;
        // SAFETY: live instance handle; the out-pointer is a valid local.
        let s = unsafe { get(self.c(), c::fmi2Terminated, &mut done) };
        if check("fmi2GetBooleanStatus", s).is_err() || done == 0 {
            return None;
        }
        let mut last = fallback;
        if let Some(get) = f.get_real_status {
            self.dead("fmi2GetRealStatus").ok()?;
            let mut x = f64::NAN;
            // SAFETY: live instance handle; the out-pointer is a valid local.
            let s = unsafe { get(self.c(), c::fmi2LastSuccessfulTime, &mut x) };
            if check("fmi2GetRealStatus", s).is_ok() && x.is_finite() {
                last = x;
            }
        }
        Some(last)
    }

    /// Set values of one kind, converted from `f64`: one value per value reference, except that
    /// an FMI 3 array variable takes all its elements (`vals.len()` = the number of elements of
    /// the `vrs`, `nValues`). An integer value outside its C type or not whole is refused (never
    /// saturated or truncated), naming the value reference and the range.
    pub fn set(&mut self, kind: ValueKind, vrs: &[Vr], vals: &[f64]) -> Result<(), Failure> {
        if vrs.len() != vals.len() && !(matches!(self.lib.fns, Fns::V3(_)) && vrs.len() < vals.len()) {
            return Err(Failure { function: "set", outcome: "not called: length mismatch".into(), fatal: false });
        }
        if vrs.is_empty() {
            return Ok(());
        }
        self.dead("set")?;
        check_ints(kind, vrs, vals)?;
        // `c` is the live instance handle and `p` points to the `n` value references, `nv` values, in every call below.
        let (c, n, p, nv) = (self.c(), vrs.len(), vrs.as_ptr(), vals.len());
        let (name, s) = match &self.lib.fns {
            Fns::V2(f) => match kind {
                // SAFETY: `c` live, `p` and `vals` hold `n` elements (lengths checked equal above).
                ValueKind::F64 => ("fmi2SetReal", unsafe { (f.set_real)(c, p, n, vals.as_ptr()) }),
                ValueKind::Bool => with_buf(n, |b: &mut [c_int]| {
                    for (o, &x) in b.iter_mut().zip(vals) {
                        *o = (x != 0.0) as c_int;
                    }
                    // SAFETY: `c` live, `p` and the scratch buffer `b` hold `n` elements of the C types.
                    ("fmi2SetBoolean", unsafe { (f.set_boolean)(c, p, n, b.as_ptr()) })
                }),
                _ => with_buf(n, |b: &mut [c_int]| {
                    for (o, &x) in b.iter_mut().zip(vals) {
                        *o = x as c_int;
                    }
                    // SAFETY: as for fmi2SetBoolean.
                    ("fmi2SetInteger", unsafe { (f.set_integer)(c, p, n, b.as_ptr()) })
                }),
            },
            Fns::V3(f) => {
                macro_rules! put {
                    ($name:literal, $pair:expr, $t:ty) => {{
                        with_buf(nv, |b: &mut [$t]| {
                            for (o, &x) in b.iter_mut().zip(vals) {
                                *o = x as $t;
                            }
                            // SAFETY: `c` live; `p` holds `n` value references, `b` the `nv` values
                            // (nValues = nv, the elements of the `n` variables) of the setter's C type `$t`.
                            ($name, unsafe { ($pair.1)(c, p, n, b.as_ptr(), nv) })
                        })
                    }};
                }
                match kind {
                    // SAFETY: `c` live; `p` holds `n` value references, `vals` the `nv` values (nValues = nv).
                    ValueKind::F64 => ("fmi3SetFloat64", unsafe { (f.f64.1)(c, p, n, vals.as_ptr(), nv) }),
                    ValueKind::F32 => put!("fmi3SetFloat32", f.f32, f32),
                    ValueKind::I8 => put!("fmi3SetInt8", f.i8, i8),
                    ValueKind::U8 => put!("fmi3SetUInt8", f.u8, u8),
                    ValueKind::I16 => put!("fmi3SetInt16", f.i16, i16),
                    ValueKind::U16 => put!("fmi3SetUInt16", f.u16, u16),
                    ValueKind::I32 => put!("fmi3SetInt32", f.i32, i32),
                    ValueKind::U32 => put!("fmi3SetUInt32", f.u32, u32),
                    ValueKind::I64 => put!("fmi3SetInt64", f.i64, i64),
                    ValueKind::U64 => put!("fmi3SetUInt64", f.u64, u64),
                    ValueKind::Bool => with_buf(nv, |b: &mut [u8]| {
                        for (o, &x) in b.iter_mut().zip(vals) {
                            *o = (x != 0.0) as u8;
                        }
                        // SAFETY: `c` live; `p` holds `n` value references, the `fmi3Boolean` byte buffer `b` `nv` values.
                        ("fmi3SetBoolean", unsafe { (f.boolean.1)(c, p, n, b.as_ptr(), nv) })
                    }),
                }
            }
        };
        if s == STATUS_OK {
            return Ok(());
        }
        let r = check(name, s);
        self.guard(name, r)
    }

    /// Get values of one kind into `out`, converted to `f64` (`out.len()` as for [`RawInstance::set`]).
    /// An Int64 / UInt64 value that `f64` cannot hold exactly is refused, naming the value
    /// reference and the value ([`crate::exact`]).
    pub fn get(&mut self, kind: ValueKind, vrs: &[Vr], out: &mut [f64]) -> Result<(), Failure> {
        if vrs.len() != out.len() && !(matches!(self.lib.fns, Fns::V3(_)) && vrs.len() < out.len()) {
            return Err(Failure { function: "get", outcome: "not called: length mismatch".into(), fatal: false });
        }
        if vrs.is_empty() {
            return Ok(());
        }
        self.dead("get")?;
        // `c` is the live instance handle and `p` points to the `n` value references, room for `nv` values, below.
        let (c, n, p, nv) = (self.c(), vrs.len(), vrs.as_ptr(), out.len());
        let mut inexact: Option<(usize, i128)> = None;
        let wide = matches!(kind, ValueKind::I64 | ValueKind::U64);
        let (name, s) = match &self.lib.fns {
            Fns::V2(f) => match kind {
                // SAFETY: `c` live; `p` holds `n` value references, `out` room for `n` doubles.
                ValueKind::F64 => ("fmi2GetReal", unsafe { (f.get_real)(c, p, n, out.as_mut_ptr()) }),
                k => with_buf(n, |b: &mut [c_int]| {
                    let (name, s) = if k == ValueKind::Bool {
                        // SAFETY: `c` live; `p` holds `n` value references, `b` room for `n` `fmi2Boolean`s.
                        ("fmi2GetBoolean", unsafe { (f.get_boolean)(c, p, n, b.as_mut_ptr()) })
                    } else {
                        // SAFETY: `c` live; `p` holds `n` value references, `b` room for `n` `fmi2Integer`s.
                        ("fmi2GetInteger", unsafe { (f.get_integer)(c, p, n, b.as_mut_ptr()) })
                    };
                    for (o, &x) in out.iter_mut().zip(b.iter()) {
                        *o = if k == ValueKind::Bool { (x != 0) as i32 as f64 } else { x as f64 };
                    }
                    (name, s)
                }),
            },
            Fns::V3(f) => {
                macro_rules! take {
                    ($name:literal, $pair:expr, $t:ty) => {{
                        with_buf(nv, |b: &mut [$t]| {
                            // SAFETY: `c` live; `p` holds `n` value references, `b` room for the `nv` values
                            // (nValues = nv, the elements of the `n` variables) of the getter's C type `$t`.
                            let s = unsafe { ($pair.0)(c, p, n, b.as_mut_ptr(), nv) };
                            for (k, (o, &x)) in out.iter_mut().zip(b.iter()).enumerate() {
                                *o = x as f64;
                                #[allow(clippy::unnecessary_cast)]
                                if wide && inexact.is_none() && !crate::exact::int_is_f64(x as i128) {
                                    inexact = Some((k, x as i128));
                                }
                            }
                            ($name, s)
                        })
                    }};
                }
                match kind {
                    // SAFETY: `c` live; `p` holds `n` value references, `out` room for `nv` doubles.
                    ValueKind::F64 => ("fmi3GetFloat64", unsafe { (f.f64.0)(c, p, n, out.as_mut_ptr(), nv) }),
                    ValueKind::F32 => take!("fmi3GetFloat32", f.f32, f32),
                    ValueKind::I8 => take!("fmi3GetInt8", f.i8, i8),
                    ValueKind::U8 => take!("fmi3GetUInt8", f.u8, u8),
                    ValueKind::I16 => take!("fmi3GetInt16", f.i16, i16),
                    ValueKind::U16 => take!("fmi3GetUInt16", f.u16, u16),
                    ValueKind::I32 => take!("fmi3GetInt32", f.i32, i32),
                    ValueKind::U32 => take!("fmi3GetUInt32", f.u32, u32),
                    ValueKind::I64 => take!("fmi3GetInt64", f.i64, i64),
                    ValueKind::U64 => take!("fmi3GetUInt64", f.u64, u64),
                    ValueKind::Bool => with_buf(nv, |b: &mut [u8]| {
                        // SAFETY: `c` live; `p` holds `n` value references, `b` room for `nv` bytes: the FMU
                        // writes `fmi3Boolean`s into bytes, so a value other than 0 or 1 is never a Rust `bool`.
                        let s = unsafe { (f.boolean.0)(c, p, n, b.as_mut_ptr(), nv) };
                        for (o, &x) in out.iter_mut().zip(b.iter()) {
                            *o = (x != 0) as i32 as f64;
                        }
                        ("fmi3GetBoolean", s)
                    }),
                }
            }
        };
        if s == STATUS_OK && inexact.is_none() {
            return Ok(());
        }
        let mut r = check(name, s);
        if let (Ok(()), Some((k, x))) = (&r, inexact) {
            let at = if n == nv {
                format!("valueReference {}", vrs[k])
            } else {
                format!("value {k} of valueReferences {vrs:?}")
            };
            r = Err(Failure {
                function: name,
                outcome: format!("returned for {at}: {}", crate::exact::inexact_text(x)),
                fatal: false,
            });
        }
        self.guard(name, r)
    }

    fn state_fns(&self, function: &'static str) -> Result<StateFns, Failure> {
        self.lib.state.ok_or(Failure {
            function,
            outcome: "is not available (canGetAndSetFMUstate is false)".into(),
            fatal: false,
        })
    }

    fn names(&self) -> [&'static str; 6] {
        match self.lib.fns {
            Fns::V2(_) => [
                "fmi2GetFMUstate",
                "fmi2SetFMUstate",
                "fmi2FreeFMUstate",
                "fmi2SerializedFMUstateSize",
                "fmi2SerializeFMUstate",
                "fmi2DeSerializeFMUstate",
            ],
            Fns::V3(_) => [
                "fmi3GetFMUState",
                "fmi3SetFMUState",
                "fmi3FreeFMUState",
                "fmi3SerializedFMUStateSize",
                "fmi3SerializeFMUState",
                "fmi3DeserializeFMUState",
            ],
        }
    }

    /// Whether the FMU can serialize its state.
    pub fn can_serialize(&self) -> bool {
        self.lib.state.is_some_and(|s| s.ser.is_some())
    }

    /// The current state, serialized (needs `canSerializeFMUstate`).
    pub fn state_bytes(&mut self) -> Result<Vec<u8>, Failure> {
        let n = self.names();
        let sf = self.state_fns(n[0])?;
        let (size, ser, _) = sf.ser.ok_or(Failure {
            function: n[4],
            outcome: "is not available (canSerializeFMUstate is false)".into(),
            fatal: false,
        })?;
        self.dead(n[0])?;
        let mut st: *mut c_void = std::ptr::null_mut();
        // SAFETY: live instance; `st` is a valid out-pointer.
        let r = check(n[0], unsafe { (sf.get)(self.c(), &mut st) });
        self.guard(n[0], r)?;
        let mut len = 0usize;
        // SAFETY: `st` was just returned by the FMU; `len` is a valid out-pointer.
        let mut r = check(n[3], unsafe { size(self.c(), st, &mut len) });
        let mut bytes = Vec::new();
        if r.is_ok() {
            if len > (1 << 30) {
                r = Err(Failure {
                    function: n[3],
                    outcome: format!("returned an implausible size {len}"),
                    fatal: false,
                });
            } else {
                bytes = vec![0u8; len];
                // SAFETY: the buffer has exactly `len` bytes.
                r = check(n[4], unsafe { ser(self.c(), st, bytes.as_mut_ptr().cast(), len) }).map_err(|mut e| {
                    e.function = n[4];
                    e
                });
            }
        }
        // SAFETY: frees the state returned above (the FMU sets `st` to NULL).
        let rf = check(n[2], unsafe { (sf.free)(self.c(), &mut st) });
        self.guard(n[4], r)?;
        self.guard(n[2], rf)?;
        Ok(bytes)
    }

    /// Restore a serialized state.
    pub fn set_state_bytes(&mut self, bytes: &[u8]) -> Result<(), Failure> {
        let n = self.names();
        let sf = self.state_fns(n[1])?;
        let (_, _, de) = sf.ser.ok_or(Failure {
            function: n[5],
            outcome: "is not available (canSerializeFMUstate is false)".into(),
            fatal: false,
        })?;
        self.dead(n[5])?;
        let mut st: *mut c_void = std::ptr::null_mut();
        // SAFETY: `bytes` is a valid buffer of its length; `st` a valid out-pointer.
        let r = check(n[5], unsafe { de(self.c(), bytes.as_ptr().cast(), bytes.len(), &mut st) });
        self.guard(n[5], r)?;
        // SAFETY: `st` was just made by the FMU.
        let r = check(n[1], unsafe { (sf.set)(self.c(), st) });
        // SAFETY: frees it again.
        let rf = check(n[2], unsafe { (sf.free)(self.c(), &mut st) });
        self.guard(n[1], r)?;
        self.guard(n[2], rf)
    }

    /// Keep the current state inside the instance; returns its index.
    pub fn keep_state(&mut self) -> Result<usize, Failure> {
        let n = self.names();
        let sf = self.state_fns(n[0])?;
        self.dead(n[0])?;
        let mut st: *mut c_void = std::ptr::null_mut();
        // SAFETY: live instance; valid out-pointer.
        let r = check(n[0], unsafe { (sf.get)(self.c(), &mut st) });
        self.guard(n[0], r)?;
        let st = NonNull::new(st).ok_or(Failure {
            function: n[0],
            outcome: "returned a NULL state".into(),
            fatal: false,
        })?;
        self.states.push(FmuState(st));
        Ok(self.states.len() - 1)
    }

    /// Go back to a state kept by [`RawInstance::keep_state`].
    pub fn restore_kept(&mut self, index: usize) -> Result<(), Failure> {
        let n = self.names();
        let sf = self.state_fns(n[1])?;
        self.dead(n[1])?;
        let st = self
            .states
            .get(index)
            .ok_or(Failure { function: n[1], outcome: format!("not called: no kept state #{index}"), fatal: false })?
            .0;
        // SAFETY: `st` is a state of this instance, not yet freed.
        let r = check(n[1], unsafe { (sf.set)(self.c(), st.as_ptr()) });
        self.guard(n[1], r)
    }
}

impl Drop for RawInstance {
    fn drop(&mut self) {
        if self.fatal {
            return;
        }
        let c = self.c();
        if let Some(sf) = self.lib.state {
            for s in self.states.drain(..) {
                let mut p = s.0.as_ptr();
                // SAFETY: a state of this instance, freed once.
                unsafe { (sf.free)(c, &mut p) };
            }
        }
        let free = match self.lib.fns {
            Fns::V2(f) => f.free_instance,
            Fns::V3(f) => f.free_instance,
        };
        // SAFETY: the handle is live and freed exactly once; the callbacks and
        // environment are dropped only after this call.
        unsafe { free(c) };
    }
}

#[cfg(test)]
mod log_tests {
    use super::*;
    use torsion_core::log::MemoryLog;

    /// An FMU's log message of a megabyte (through the C logger's entry point) is cut to
    /// [`MAX_LOG_MESSAGE_CHARS`] with a note, in the log and in the last message that error
    /// messages (and from them study error cells, summary.json and stdout) quote.
    #[test]
    fn a_megabyte_log_message_is_cut_to_1000_characters_in_the_log_and_the_last_message() {
        let log = MemoryLog::new();
        let env = LogEnv { instance: "fmu".into(), sink: Arc::new(log.clone()), last: Mutex::new(String::new()) };
        let long = CString::new("é".repeat(1 << 20)).unwrap();
        let cat = CString::new("c".repeat(5000)).unwrap();
        // SAFETY: `env` is a live LogEnv and the strings are NUL-terminated CStrings that outlive the call.
        unsafe {
            torsion_fmu_log_text(&env as *const LogEnv as *mut c_void, std::ptr::null(), 3, cat.as_ptr(), long.as_ptr())
        };
        let r = log.records();
        assert_eq!(r.len(), 1);
        let m = &r[0].message;
        assert!(
            m.starts_with(&"é".repeat(MAX_LOG_MESSAGE_CHARS)) && m.ends_with("... (1048576 characters)"),
            "{}",
            &m[m.len() - 40..]
        );
        assert_eq!(m.chars().count(), MAX_LOG_MESSAGE_CHARS + "... (1048576 characters)".len());
        assert!(r[0].category.chars().count() < 300 && r[0].level == Level::Error);
        let last = env.last_message();
        assert!(
            last.chars().count() < MAX_LOG_MESSAGE_CHARS + 300 && last.contains("(1048576 characters)"),
            "{} chars",
            last.len()
        );
    }
}
