//! The FMI 3.0 C ABI: all 75 functions of `fmi3Functions.h` ([`FMI3_FUNCTIONS`];
//! the Model Exchange and Scheduled Execution ones answer `fmi3Error`), beside the
//! FMI 2.0 set of [`crate::ffi`] in the same binary. With [`crate::abi`] and [`crate::ffi`] this is the only `unsafe`
//! code of the crate; the bodies are the safe [`crate::slave::Slave`] shared
//! with FMI 2.0.
//!
//! Every entry point that takes an instance runs its body through
//! [`crate::abi::call`]: the instance pointer is checked against the registry
//! (created by `fmi3InstantiateCoSimulation`, not freed, not an FMI 2.0
//! instance), the allowed-state mask ([`crate::slave::mask3`]) is checked
//! before the body, and panics are caught (logged, `fmi3Error`, state `Error`).
//!
//! Values: `Float64`, `Int32` and `Boolean` variables (the block's Real, Integer
//! and Boolean); the other types have no variables, so a call with value
//! references is `fmi3Error` and one with `nValueReferences = 0` is `fmi3OK`.
//! Arrays ([`crate::arrays`]) are read and written with their one value
//! reference and all their elements (`nValues` counts elements).
//! `fmi3Boolean` arguments are read as bytes (any non-zero byte is true).
//!
//! Not provided, each `fmi3Error` with a log message: Model Exchange and
//! Scheduled Execution (their instantiation and their own functions), Event Mode (`eventModeUsed` must be false;
//! `fmi3EnterEventMode`, `fmi3EnterStepMode`, `fmi3UpdateDiscreteStates`,
//! `fmi3EvaluateDiscreteStates`), Configuration Mode, clocks, intermediate
//! update, early return, directional and adjoint derivatives, output
//! derivatives, variable-dependency queries.
//!
//! # Safety
//!
//! Every entry point has the FMI 3.0 contract, checked as in [`crate::ffi`] (its "Safety"
//! section): pointers with announced lengths, strings, non-overlapping calls on one instance, any
//! instance or FMU-state pointer. The `logMessage` callback accepts `instanceEnvironment` for the
//! life of the instance; the output pointers of [`fmi3DoStep`] are null or point to one element.
#![allow(unsafe_code)]
// an FMI C ABI module: each unsafe block carries a `// SAFETY:` comment
// FMI names and signatures; the entry points share the contract of the module's "Safety" section.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use crate::abi::{call, emit, opt_str, panic_text, register, slice_in, slice_out, Component, Logger3, Sink};
use crate::abi::{ERROR, OK};
use crate::ffi::BUILD_TAG;
use crate::slave::{mask3, FmiVersion, Slave};
use std::ffi::{c_char, c_int, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

/// `fmi3Instance`: an instance pointer from [`fmi3InstantiateCoSimulation`], looked up in a registry on every call.
pub type Fmi3Instance = *mut c_void;
/// `fmi3FMUState`: an FMU-state pointer from [`fmi3GetFMUState`] or [`fmi3DeserializeFMUState`], looked up likewise.
pub type Fmi3FmuState = *mut c_void;
/// `fmi3Status` ([`crate::abi::OK`] ... [`crate::abi::FATAL`]).
pub type Fmi3Status = c_int;
/// `fmi3Boolean` (C `bool`), read as a byte.
pub type Fmi3Boolean = u8;
/// `fmi3String`: a NUL-terminated C string.
pub type Fmi3String = *const c_char;
/// `fmi3ValueReference`.
pub type Fmi3ValueReference = u32;
const API: FmiVersion = FmiVersion::Fmi3;

fn b(x: Fmi3Boolean) -> bool {
    x != 0
}

/// Write `v` through an optional output pointer of the importer (null: skipped).
unsafe fn put<T>(p: *mut T, v: T) {
    if !p.is_null() && p.is_aligned() {
        // SAFETY: non-null, aligned pointer to one element the importer owns for the call.
        *p = v;
    }
}

// ───────────────────────── version, logging ─────────────────────────

/// `fmi3GetVersion` (FMI 3.0 §2.2.5): `"3.0"`.
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3SetDebugLogging` (FMI 3.0 §2.3.1): as `fmi2SetDebugLogging` ([`crate::ffi::fmi2SetDebugLogging`]).
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: Fmi3Instance,
    logging_on: Fmi3Boolean,
    n: usize,
    categories: *const Fmi3String,
) -> Fmi3Status {
    call(c, "fmi3SetDebugLogging", API, mask3::SET_DEBUG_LOGGING, |comp| {
        let cats = slice_in(categories, n, "categories")?;
        // SAFETY: each of the `n` category names is null or NUL-terminated (the FMI contract).
        unsafe { crate::abi::check_categories("fmi3SetDebugLogging", cats) }?;
        comp.slave.logging_on = b(logging_on);
        Ok(OK)
    })
}

// ───────────────────────── creation and destruction ─────────────────────────

/// `resourcePath`: an absolute folder path (FMI 3.0), a `file:` URI is accepted too.
fn resource_dir(p: &str) -> Result<PathBuf, String> {
    if p.get(..5).is_some_and(|s| s.eq_ignore_ascii_case("file:")) {
        return crate::uri::file_uri_to_path(p);
    }
    let path = PathBuf::from(p);
    if !path.is_absolute() {
        return Err(format!("resourcePath '{p}' is not an absolute path"));
    }
    Ok(path)
}

/// Report an instantiation function of an interface type this FMU does not provide.
unsafe fn not_provided(func: &str, what: &str, env: *mut c_void, log: Option<Logger3>) -> Fmi3Instance {
    let msg = format!("{func}: this FMU provides {what}only Co-Simulation (fmi3InstantiateCoSimulation)");
    emit(Sink::Fmi3(log), env, c"", ERROR, "logStatusError", &msg);
    std::ptr::null_mut()
}

/// `fmi3InstantiateModelExchange` (FMI 3.0 §2.3.1): not provided; null, with the reason sent to the logger.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _name: Fmi3String,
    _token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    env: *mut c_void,
    log: Option<Logger3>,
) -> Fmi3Instance {
    not_provided("fmi3InstantiateModelExchange", "no Model Exchange interface, ", env, log)
}

/// `fmi3InstantiateScheduledExecution` (FMI 3.0 §2.3.1): not provided; null, with the reason sent to the logger.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _name: Fmi3String,
    _token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    env: *mut c_void,
    log: Option<Logger3>,
    _clock_update: Option<torsion_fmi_schema::c::fmi3ClockUpdateCallback>,
    _lock: Option<torsion_fmi_schema::c::fmi3LockPreemptionCallback>,
    _unlock: Option<torsion_fmi_schema::c::fmi3UnlockPreemptionCallback>,
) -> Fmi3Instance {
    not_provided("fmi3InstantiateScheduledExecution", "no Scheduled Execution interface, ", env, log)
}

/// `fmi3InstantiateCoSimulation` (FMI 3.0 §2.3.1): builds the block from `resources/torsion.json` under
/// `resourcePath` (an absolute path or a `file:` URI) after checking `instantiationToken`; `eventModeUsed`
/// must be false and `requiredIntermediateVariables` empty. Null on failure, with the reason sent to the logger.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: Fmi3String,
    token: Fmi3String,
    resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    _early_return_allowed: Fmi3Boolean,
    required_intermediate: *const Fmi3ValueReference,
    n_required_intermediate: usize,
    env: *mut c_void,
    log: Option<Logger3>,
    _intermediate_update: Option<torsion_fmi_schema::c::fmi3IntermediateUpdateCallback>,
) -> Fmi3Instance {
    let name = opt_str(instance_name).unwrap_or_default();
    let cname = CString::new(name.replace('\0', " ")).unwrap_or_default();
    let func = "fmi3InstantiateCoSimulation";
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<Slave, String> {
        if name.is_empty() {
            return Err(format!("{func}: instanceName is null or empty"));
        }
        if b(event_mode_used) {
            return Err(format!(
                "{func}: eventModeUsed = true, but this FMU has no Event Mode (hasEventMode=\"false\")"
            ));
        }
        if n_required_intermediate > 0 {
            // SAFETY: checked slice of the importer's array (or an error for null).
            let vrs =
                unsafe { slice_in(required_intermediate, n_required_intermediate, "requiredIntermediateVariables") }?;
            return Err(format!(
                "{func}: requiredIntermediateVariables = {vrs:?}, but this FMU provides no intermediate update"
            ));
        }
        // SAFETY: NUL-terminated strings from the importer (or null, handled).
        let token = unsafe { opt_str(token) }.ok_or_else(|| format!("{func}: instantiationToken is null"))?;
        // SAFETY: as `instantiationToken`.
        let loc = unsafe { opt_str(resource_path) }
            .ok_or_else(|| format!("{func}: resourcePath is null; this FMU needs its resources/torsion.json"))?;
        let dir = resource_dir(&loc).map_err(|e| format!("{func}: {e}"))?;
        Slave::from_resources(API, &name, &token, &dir, b(logging_on)).map_err(|e| format!("{func}: {e}"))
    }));
    let sink = Sink::Fmi3(log);
    let msg = match r {
        Ok(Ok(slave)) => {
            // SAFETY: `logMessage` and `instanceEnvironment` are the importer's arguments.
            let comp = unsafe { Component::new(cname, sink, env, slave) };
            if b(logging_on) {
                let s = &comp.slave;
                comp.log(OK, "logAll", &format!("{func}: {} ({}), {BUILD_TAG}", s.cfg.kind, s.cfg.guid));
            }
            return register(comp);
        }
        Ok(Err(m)) => m,
        Err(p) => format!("{func}: internal panic: {}", panic_text(p.as_ref())),
    };
    emit(sink, env, &cname, ERROR, "logStatusError", &msg);
    std::ptr::null_mut()
}

/// `fmi3FreeInstance` (FMI 3.0 §2.3.1): frees the instance and every FMU state it created that the
/// importer has not freed. Null is a no-op; a pointer this library did not hand out is reported on stderr.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) {
    crate::abi::free_instance(c, "fmi3FreeInstance", API)
}

// ───────────────────────── initialization, termination, reset ─────────────────────────

/// `fmi3EnterInitializationMode` (FMI 3.0 §2.3.2): a finite `startTime` and, if defined, a finite
/// `stopTime >= startTime`; the tolerance is ignored.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: Fmi3Instance,
    _tolerance_defined: Fmi3Boolean,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: Fmi3Boolean,
    stop_time: f64,
) -> Fmi3Status {
    let func = "fmi3EnterInitializationMode";
    call(c, func, API, mask3::ENTER_INITIALIZATION_MODE, |comp| {
        comp.slave.setup_experiment(func, start_time, b(stop_time_defined).then_some(stop_time))?;
        comp.slave.enter_initialization().map(|_| OK)
    })
}

/// `fmi3ExitInitializationMode` (FMI 3.0 §2.3.3): to Step Mode, ready for [`fmi3DoStep`].
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: Fmi3Instance) -> Fmi3Status {
    call(c, "fmi3ExitInitializationMode", API, mask3::EXIT_INITIALIZATION_MODE, |comp| {
        comp.slave.exit_initialization().map(|_| OK)
    })
}

/// `fmi3EnterEventMode` (FMI 3.0 §4.2.1): Error, the FMU has no Event Mode.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(c: Fmi3Instance) -> Fmi3Status {
    call(c, "fmi3EnterEventMode", API, mask3::UNSUPPORTED, |_| {
        Err("fmi3EnterEventMode: this FMU has no Event Mode (hasEventMode=\"false\")".into())
    })
}

/// `fmi3Terminate` (FMI 3.0 §2.3.4).
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(c: Fmi3Instance) -> Fmi3Status {
    call(c, "fmi3Terminate", API, mask3::TERMINATE, |comp| comp.slave.terminate().map(|_| OK))
}

/// `fmi3Reset` (FMI 3.0 §2.3.1): back to Instantiated with the baked values re-applied; allowed in every state.
#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(c: Fmi3Instance) -> Fmi3Status {
    call(c, "fmi3Reset", API, mask3::RESET, |comp| comp.slave.reset().map(|_| OK))
}

// ───────────────────────── get and set values ─────────────────────────

/// Get and set of the types with variables whose values pass through unchanged (Float64 with the
/// independent variable `time`, Int32).
macro_rules! numeric {
    ($($get:ident, $set:ident, $t:ty, $slave_get:ident, $slave_set:ident;)*) => {$(
        #[doc = concat!("`", stringify!($get), "` (FMI 3.0 §2.2.7.2): `nValues` values of")]
        /// `nValueReferences` variables (an array counts all its elements).
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            values: *mut $t,
            n: usize,
        ) -> Fmi3Status {
            let func = stringify!($get);
            call(c, func, API, mask3::GET, |comp| {
                comp.slave.$slave_get(func, slice_in(vr, nvr, "valueReferences")?, slice_out(values, n, "values")?).map(|_| OK)
            })
        }

        #[doc = concat!("`", stringify!($set), "` (FMI 3.0 §2.2.7.2): an array is set whole; a non-finite")]
        /// or out-of-range value, or a variable not settable in the current state, is Error naming the variable.
        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            values: *const $t,
            n: usize,
        ) -> Fmi3Status {
            let func = stringify!($set);
            call(c, func, API, mask3::SET, |comp| {
                let vrs = comp.slave.expand(func, slice_in(vr, nvr, "valueReferences")?, n)?;
                comp.slave.$slave_set(&vrs, slice_in(values, n, "values")?).map(|_| OK)
            })
        }
    )*};
}

numeric! {
    fmi3GetFloat64, fmi3SetFloat64, f64, get_float64, set_real;
    fmi3GetInt32, fmi3SetInt32, i32, get_int32, set_integer;
}

/// `fmi3GetBoolean` (FMI 3.0 §2.2.7.2): written as bytes 0 / 1.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBoolean(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut Fmi3Boolean,
    n: usize,
) -> Fmi3Status {
    let func = "fmi3GetBoolean";
    call(c, func, API, mask3::GET, |comp| {
        let vrs = comp.slave.expand(func, slice_in(vr, nvr, "valueReferences")?, n)?;
        let out = slice_out(values, n, "values")?;
        let mut v = vec![false; n];
        comp.slave.get_boolean(&vrs, &mut v)?;
        for (o, x) in out.iter_mut().zip(v) {
            *o = x as Fmi3Boolean;
        }
        Ok(OK)
    })
}

/// `fmi3SetBoolean` (FMI 3.0 §2.2.7.2): any non-zero byte is true.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBoolean(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const Fmi3Boolean,
    n: usize,
) -> Fmi3Status {
    let func = "fmi3SetBoolean";
    call(c, func, API, mask3::SET, |comp| {
        let vrs = comp.slave.expand(func, slice_in(vr, nvr, "valueReferences")?, n)?;
        let v: Vec<bool> = slice_in(values, n, "values")?.iter().map(|&x| b(x)).collect();
        comp.slave.set_boolean(&vrs, &v).map(|_| OK)
    })
}

/// Get and set functions of the types this FMU has no variables of.
macro_rules! no_variables {
    ($($get:ident, $set:ident, $ty:literal, $t:ty;)*) => {$(
        #[doc = concat!("`", stringify!($get), "` (FMI 3.0 §2.2.7.2): the FMU has no ", $ty, " variables,")]
        /// so any value reference is Error.
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            _values: *mut $t,
            _n: usize,
        ) -> Fmi3Status {
            call(c, stringify!($get), API, mask3::GET, |comp| {
                comp.slave.none_of_type(stringify!($get), $ty, slice_in(vr, nvr, "valueReferences")?).map(|_| OK)
            })
        }

        #[doc = concat!("`", stringify!($set), "` (FMI 3.0 §2.2.7.2): the FMU has no ", $ty, " variables,")]
        /// so any value reference is Error.
        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            _values: *const $t,
            _n: usize,
        ) -> Fmi3Status {
            call(c, stringify!($set), API, mask3::SET, |comp| {
                comp.slave.none_of_type(stringify!($set), $ty, slice_in(vr, nvr, "valueReferences")?).map(|_| OK)
            })
        }
    )*};
}

no_variables! {
    fmi3GetFloat32, fmi3SetFloat32, "Float32", torsion_fmi_schema::c::fmi3Float32;
    fmi3GetInt8, fmi3SetInt8, "Int8", torsion_fmi_schema::c::fmi3Int8;
    fmi3GetUInt8, fmi3SetUInt8, "UInt8", torsion_fmi_schema::c::fmi3UInt8;
    fmi3GetInt16, fmi3SetInt16, "Int16", torsion_fmi_schema::c::fmi3Int16;
    fmi3GetUInt16, fmi3SetUInt16, "UInt16", torsion_fmi_schema::c::fmi3UInt16;
    fmi3GetUInt32, fmi3SetUInt32, "UInt32", torsion_fmi_schema::c::fmi3UInt32;
    fmi3GetInt64, fmi3SetInt64, "Int64", torsion_fmi_schema::c::fmi3Int64;
    fmi3GetUInt64, fmi3SetUInt64, "UInt64", torsion_fmi_schema::c::fmi3UInt64;
    fmi3GetString, fmi3SetString, "String", torsion_fmi_schema::c::fmi3String;
}

/// `fmi3GetBinary` (FMI 3.0 §2.2.7.2): the FMU has no Binary variables, so any value reference is Error.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    _sizes: *mut usize,
    _values: *mut *const u8,
    _n: usize,
) -> Fmi3Status {
    call(c, "fmi3GetBinary", API, mask3::GET, |comp| {
        comp.slave.none_of_type("fmi3GetBinary", "Binary", slice_in(vr, nvr, "valueReferences")?).map(|_| OK)
    })
}

/// `fmi3SetBinary` (FMI 3.0 §2.2.7.2): the FMU has no Binary variables, so any value reference is Error.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    _sizes: *const usize,
    _values: *const *const u8,
    _n: usize,
) -> Fmi3Status {
    call(c, "fmi3SetBinary", API, mask3::SET, |comp| {
        comp.slave.none_of_type("fmi3SetBinary", "Binary", slice_in(vr, nvr, "valueReferences")?).map(|_| OK)
    })
}

/// `fmi3GetClock` (FMI 3.0 §2.2.8.4): the FMU has no clocks, so any value reference is Error.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetClock(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    _values: *mut Fmi3Boolean,
) -> Fmi3Status {
    call(c, "fmi3GetClock", API, mask3::UNSUPPORTED, |comp| {
        comp.slave.none_of_type("fmi3GetClock", "Clock", slice_in(vr, nvr, "valueReferences")?).map(|_| OK)
    })
}

/// `fmi3SetClock` (FMI 3.0 §2.2.8.4): the FMU has no clocks, so any value reference is Error.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetClock(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    _values: *const Fmi3Boolean,
) -> Fmi3Status {
    call(c, "fmi3SetClock", API, mask3::UNSUPPORTED, |comp| {
        comp.slave.none_of_type("fmi3SetClock", "Clock", slice_in(vr, nvr, "valueReferences")?).map(|_| OK)
    })
}

// ───────────────────────── unsupported: dependencies, derivatives, configuration, clocks, events ─────────────────────────

/// Functions of features this FMU does not have: `fmi3Error` with the reason.
macro_rules! unsupported {
    ($($(#[$doc:meta])* $name:ident ( $($arg:ident : $ty:ty),* ) => $why:literal;)*) => {$(
        $(#[$doc])*
        #[doc = concat!("Not supported, Error: ", $why, ".")]
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi3Instance, $($arg: $ty),*) -> Fmi3Status {
            $(let _ = $arg;)*
            call(c, stringify!($name), API, mask3::UNSUPPORTED, |_| {
                Err(format!("{} is not supported: {}", stringify!($name), $why))
            })
        }
    )*};
}

unsupported! {
    /// `fmi3GetNumberOfVariableDependencies` (FMI 3.0 §2.2.9).
    fmi3GetNumberOfVariableDependencies(vr: Fmi3ValueReference, n: *mut usize)
        => "the dependencies are declared in modelDescription.xml (ModelStructure)";
    /// `fmi3GetVariableDependencies` (FMI 3.0 §2.2.9).
    fmi3GetVariableDependencies(dependent: Fmi3ValueReference, e_dep: *mut usize, independents: *mut Fmi3ValueReference,
        e_ind: *mut usize, kinds: *mut c_int, n: usize)
        => "the dependencies are declared in modelDescription.xml (ModelStructure)";
    /// `fmi3GetDirectionalDerivative` (FMI 3.0 §2.2.12).
    fmi3GetDirectionalDerivative(unknowns: *const Fmi3ValueReference, n_unknowns: usize, knowns: *const Fmi3ValueReference,
        n_knowns: usize, seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize)
        => "providesDirectionalDerivatives is not set";
    /// `fmi3GetAdjointDerivative` (FMI 3.0 §2.2.12).
    fmi3GetAdjointDerivative(unknowns: *const Fmi3ValueReference, n_unknowns: usize, knowns: *const Fmi3ValueReference,
        n_knowns: usize, seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize)
        => "providesAdjointDerivatives is not set";
    /// `fmi3EnterConfigurationMode` (FMI 3.0 §2.3.2).
    fmi3EnterConfigurationMode() => "the FMU has no structural parameters";
    /// `fmi3ExitConfigurationMode` (FMI 3.0 §2.3.6).
    fmi3ExitConfigurationMode() => "the FMU has no structural parameters (Configuration Mode is never entered)";
    /// `fmi3GetIntervalDecimal` (FMI 3.0 §2.2.8.4).
    fmi3GetIntervalDecimal(vr: *const Fmi3ValueReference, nvr: usize, intervals: *mut f64, qualifiers: *mut c_int)
        => "the FMU has no clocks";
    /// `fmi3GetIntervalFraction` (FMI 3.0 §2.2.8.4).
    fmi3GetIntervalFraction(vr: *const Fmi3ValueReference, nvr: usize, counters: *mut u64, resolutions: *mut u64,
        qualifiers: *mut c_int)
        => "the FMU has no clocks";
    /// `fmi3GetShiftDecimal` (FMI 3.0 §2.2.8.4).
    fmi3GetShiftDecimal(vr: *const Fmi3ValueReference, nvr: usize, shifts: *mut f64) => "the FMU has no clocks";
    /// `fmi3GetShiftFraction` (FMI 3.0 §2.2.8.4).
    fmi3GetShiftFraction(vr: *const Fmi3ValueReference, nvr: usize, counters: *mut u64, resolutions: *mut u64)
        => "the FMU has no clocks";
    /// `fmi3SetIntervalDecimal` (FMI 3.0 §2.2.8.4).
    fmi3SetIntervalDecimal(vr: *const Fmi3ValueReference, nvr: usize, intervals: *const f64) => "the FMU has no clocks";
    /// `fmi3SetIntervalFraction` (FMI 3.0 §2.2.8.4).
    fmi3SetIntervalFraction(vr: *const Fmi3ValueReference, nvr: usize, counters: *const u64, resolutions: *const u64)
        => "the FMU has no clocks";
    /// `fmi3SetShiftDecimal` (FMI 3.0 §2.2.8.4).
    fmi3SetShiftDecimal(vr: *const Fmi3ValueReference, nvr: usize, shifts: *const f64) => "the FMU has no clocks";
    /// `fmi3SetShiftFraction` (FMI 3.0 §2.2.8.4).
    fmi3SetShiftFraction(vr: *const Fmi3ValueReference, nvr: usize, counters: *const u64, resolutions: *const u64)
        => "the FMU has no clocks";
    /// `fmi3EvaluateDiscreteStates` (FMI 3.0 §2.3.5).
    fmi3EvaluateDiscreteStates() => "providesEvaluateDiscreteStates is not set";
    /// `fmi3UpdateDiscreteStates` (FMI 3.0 §2.3.5).
    fmi3UpdateDiscreteStates(needs_update: *mut Fmi3Boolean, terminate: *mut Fmi3Boolean, nominals: *mut Fmi3Boolean,
        values: *mut Fmi3Boolean, next_defined: *mut Fmi3Boolean, next_time: *mut f64)
        => "the FMU has no Event Mode (hasEventMode=\"false\")";
    /// `fmi3GetOutputDerivatives` (FMI 3.0 §4.1.2).
    fmi3GetOutputDerivatives(vr: *const Fmi3ValueReference, nvr: usize, orders: *const i32, values: *mut f64, n: usize)
        => "maxOutputDerivativeOrder = 0";
    /// `fmi3EnterContinuousTimeMode` (FMI 3.0 §2.3.5).
    fmi3EnterContinuousTimeMode() => "Model Exchange only; this is a Co-Simulation FMU";
    /// `fmi3CompletedIntegratorStep` (FMI 3.0 §3.2.1).
    fmi3CompletedIntegratorStep(no_set_prior: Fmi3Boolean, enter_event_mode: *mut Fmi3Boolean, terminate: *mut Fmi3Boolean)
        => "Model Exchange only; this is a Co-Simulation FMU";
    /// `fmi3SetTime` (FMI 3.0 §3.2.1).
    fmi3SetTime(time: f64) => "Model Exchange only; this is a Co-Simulation FMU";
    /// `fmi3SetContinuousStates` (FMI 3.0 §3.2.1).
    fmi3SetContinuousStates(x: *const f64, nx: usize) => "Model Exchange only; this is a Co-Simulation FMU";
    /// `fmi3GetContinuousStateDerivatives` (FMI 3.0 §3.2.1).
    fmi3GetContinuousStateDerivatives(dx: *mut f64, nx: usize) => "Model Exchange only; this is a Co-Simulation FMU";
    /// `fmi3GetEventIndicators` (FMI 3.0 §3.2.1).
    fmi3GetEventIndicators(z: *mut f64, nz: usize) => "Model Exchange only; this is a Co-Simulation FMU";
    /// `fmi3GetContinuousStates` (FMI 3.0 §2.3.3).
    fmi3GetContinuousStates(x: *mut f64, nx: usize) => "Model Exchange only; this is a Co-Simulation FMU";
    /// `fmi3GetNominalsOfContinuousStates` (FMI 3.0 §2.3.3).
    fmi3GetNominalsOfContinuousStates(x: *mut f64, nx: usize) => "Model Exchange only; this is a Co-Simulation FMU";
    /// `fmi3GetNumberOfEventIndicators` (FMI 3.0 §2.3.2).
    fmi3GetNumberOfEventIndicators(n: *mut usize) => "Model Exchange only; this is a Co-Simulation FMU";
    /// `fmi3GetNumberOfContinuousStates` (FMI 3.0 §2.3.2).
    fmi3GetNumberOfContinuousStates(n: *mut usize) => "Model Exchange only; this is a Co-Simulation FMU";
    /// `fmi3ActivateModelPartition` (FMI 3.0 §5.2.1).
    fmi3ActivateModelPartition(clock: Fmi3ValueReference, activation_time: f64)
        => "Scheduled Execution only; this is a Co-Simulation FMU";
}

// ───────────────────────── FMU state ─────────────────────────

/// `fmi3GetFMUState` (FMI 3.0 §2.2.7.4): as [`crate::ffi::fmi2GetFMUstate`].
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    call(c, "fmi3GetFMUState", API, mask3::FMU_STATE, |comp| crate::abi::get_state(comp, state))
}

/// `fmi3SetFMUState` (FMI 3.0 §2.2.7.4): as [`crate::ffi::fmi2SetFMUstate`].
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(c: Fmi3Instance, state: Fmi3FmuState) -> Fmi3Status {
    call(c, "fmi3SetFMUState", API, mask3::FMU_STATE, |comp| crate::abi::set_state("fmi3SetFMUState", comp, state))
}

/// `fmi3FreeFMUState` (FMI 3.0 §2.2.7.4): as [`crate::ffi::fmi2FreeFMUstate`].
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    call(c, "fmi3FreeFMUState", API, mask3::FMU_STATE, |_| crate::abi::free_state(state))
}

/// `fmi3SerializedFMUStateSize` (FMI 3.0 §2.2.7.4): as [`crate::ffi::fmi2SerializedFMUstateSize`].
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    size: *mut usize,
) -> Fmi3Status {
    call(c, "fmi3SerializedFMUStateSize", API, mask3::FMU_STATE, |_| crate::abi::state_size(state, size))
}

/// `fmi3SerializeFMUState` (FMI 3.0 §2.2.7.4): as [`crate::ffi::fmi2SerializeFMUstate`].
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    bytes: *mut u8,
    size: usize,
) -> Fmi3Status {
    call(c, "fmi3SerializeFMUState", API, mask3::FMU_STATE, |_| {
        crate::abi::serialize_state("fmi3SerializeFMUState", state, bytes, size)
    })
}

/// `fmi3DeserializeFMUState` (FMI 3.0 §2.2.7.4): as [`crate::ffi::fmi2DeSerializeFMUstate`]; a state
/// saved by an FMI 2.0 instance is refused.
#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: Fmi3Instance,
    bytes: *const u8,
    size: usize,
    state: *mut Fmi3FmuState,
) -> Fmi3Status {
    call(c, "fmi3DeserializeFMUState", API, mask3::FMU_STATE, |comp| {
        crate::abi::deserialize_state("fmi3DeserializeFMUState", comp, bytes, size, state)
    })
}

// ───────────────────────── stepping ─────────────────────────

/// `fmi3EnterStepMode` (FMI 3.0 §2.3.5): Error, only allowed in Event Mode, which is never entered.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(c: Fmi3Instance) -> Fmi3Status {
    call(c, "fmi3EnterStepMode", API, mask3::ENTER_STEP_MODE, |_| {
        Err("fmi3EnterStepMode: only allowed in Event Mode, which this FMU never enters".into())
    })
}

/// `fmi3DoStep` (FMI 3.0 §4.2.1): as [`crate::ffi::fmi2DoStep`]; `eventHandlingNeeded`, `terminateSimulation`
/// and `earlyReturn` are always false, `lastSuccessfulTime` is the time reached; null output pointers are skipped.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    c: Fmi3Instance,
    t: f64,
    h: f64,
    _no_set_prior: Fmi3Boolean,
    event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    early_return: *mut Fmi3Boolean,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    call(c, "fmi3DoStep", API, mask3::DO_STEP, |comp| {
        comp.slave.do_step("fmi3DoStep", t, h)?;
        // SAFETY: optional output pointers of the importer, checked by `put`.
        unsafe {
            put(event_handling_needed, 0);
            put(terminate_simulation, 0);
            put(early_return, 0);
            put(last_successful_time, comp.slave.inst.time());
        }
        Ok(OK)
    })
}

/// The FMI 3.0 functions this binary exports: every function of `fmi3Functions.h`
/// (importers such as FMPy bind them all), in its order; the Model Exchange and
/// Scheduled Execution ones answer `fmi3Error`.
pub const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

// Every entry point has exactly the C type of its typedef in fmi3FunctionTypes.h: the types of
// `torsion_fmi_schema::c` are checked against the official header (components/fmi-schema/tests/c_headers.rs),
// and an entry point whose signature differs does not compile.
const _: () = {
    use torsion_fmi_schema::c::*;
    let _: fmi3GetVersionTYPE = fmi3GetVersion;
    let _: fmi3SetDebugLoggingTYPE = fmi3SetDebugLogging;
    let _: fmi3InstantiateModelExchangeTYPE = fmi3InstantiateModelExchange;
    let _: fmi3InstantiateCoSimulationTYPE = fmi3InstantiateCoSimulation;
    let _: fmi3InstantiateScheduledExecutionTYPE = fmi3InstantiateScheduledExecution;
    let _: fmi3FreeInstanceTYPE = fmi3FreeInstance;
    let _: fmi3EnterInitializationModeTYPE = fmi3EnterInitializationMode;
    let _: fmi3ExitInitializationModeTYPE = fmi3ExitInitializationMode;
    let _: fmi3EnterEventModeTYPE = fmi3EnterEventMode;
    let _: fmi3TerminateTYPE = fmi3Terminate;
    let _: fmi3ResetTYPE = fmi3Reset;
    let _: fmi3GetFloat32TYPE = fmi3GetFloat32;
    let _: fmi3GetFloat64TYPE = fmi3GetFloat64;
    let _: fmi3GetInt8TYPE = fmi3GetInt8;
    let _: fmi3GetUInt8TYPE = fmi3GetUInt8;
    let _: fmi3GetInt16TYPE = fmi3GetInt16;
    let _: fmi3GetUInt16TYPE = fmi3GetUInt16;
    let _: fmi3GetInt32TYPE = fmi3GetInt32;
    let _: fmi3GetUInt32TYPE = fmi3GetUInt32;
    let _: fmi3GetInt64TYPE = fmi3GetInt64;
    let _: fmi3GetUInt64TYPE = fmi3GetUInt64;
    let _: fmi3GetBooleanTYPE = fmi3GetBoolean;
    let _: fmi3GetStringTYPE = fmi3GetString;
    let _: fmi3GetBinaryTYPE = fmi3GetBinary;
    let _: fmi3GetClockTYPE = fmi3GetClock;
    let _: fmi3SetFloat32TYPE = fmi3SetFloat32;
    let _: fmi3SetFloat64TYPE = fmi3SetFloat64;
    let _: fmi3SetInt8TYPE = fmi3SetInt8;
    let _: fmi3SetUInt8TYPE = fmi3SetUInt8;
    let _: fmi3SetInt16TYPE = fmi3SetInt16;
    let _: fmi3SetUInt16TYPE = fmi3SetUInt16;
    let _: fmi3SetInt32TYPE = fmi3SetInt32;
    let _: fmi3SetUInt32TYPE = fmi3SetUInt32;
    let _: fmi3SetInt64TYPE = fmi3SetInt64;
    let _: fmi3SetUInt64TYPE = fmi3SetUInt64;
    let _: fmi3SetBooleanTYPE = fmi3SetBoolean;
    let _: fmi3SetStringTYPE = fmi3SetString;
    let _: fmi3SetBinaryTYPE = fmi3SetBinary;
    let _: fmi3SetClockTYPE = fmi3SetClock;
    let _: fmi3GetNumberOfVariableDependenciesTYPE = fmi3GetNumberOfVariableDependencies;
    let _: fmi3GetVariableDependenciesTYPE = fmi3GetVariableDependencies;
    let _: fmi3GetFMUStateTYPE = fmi3GetFMUState;
    let _: fmi3SetFMUStateTYPE = fmi3SetFMUState;
    let _: fmi3FreeFMUStateTYPE = fmi3FreeFMUState;
    let _: fmi3SerializedFMUStateSizeTYPE = fmi3SerializedFMUStateSize;
    let _: fmi3SerializeFMUStateTYPE = fmi3SerializeFMUState;
    let _: fmi3DeserializeFMUStateTYPE = fmi3DeserializeFMUState;
    let _: fmi3GetDirectionalDerivativeTYPE = fmi3GetDirectionalDerivative;
    let _: fmi3GetAdjointDerivativeTYPE = fmi3GetAdjointDerivative;
    let _: fmi3EnterConfigurationModeTYPE = fmi3EnterConfigurationMode;
    let _: fmi3ExitConfigurationModeTYPE = fmi3ExitConfigurationMode;
    let _: fmi3GetIntervalDecimalTYPE = fmi3GetIntervalDecimal;
    let _: fmi3GetIntervalFractionTYPE = fmi3GetIntervalFraction;
    let _: fmi3GetShiftDecimalTYPE = fmi3GetShiftDecimal;
    let _: fmi3GetShiftFractionTYPE = fmi3GetShiftFraction;
    let _: fmi3SetIntervalDecimalTYPE = fmi3SetIntervalDecimal;
    let _: fmi3SetIntervalFractionTYPE = fmi3SetIntervalFraction;
    let _: fmi3SetShiftDecimalTYPE = fmi3SetShiftDecimal;
    let _: fmi3SetShiftFractionTYPE = fmi3SetShiftFraction;
    let _: fmi3EvaluateDiscreteStatesTYPE = fmi3EvaluateDiscreteStates;
    let _: fmi3UpdateDiscreteStatesTYPE = fmi3UpdateDiscreteStates;
    let _: fmi3EnterContinuousTimeModeTYPE = fmi3EnterContinuousTimeMode;
    let _: fmi3CompletedIntegratorStepTYPE = fmi3CompletedIntegratorStep;
    let _: fmi3SetTimeTYPE = fmi3SetTime;
    let _: fmi3SetContinuousStatesTYPE = fmi3SetContinuousStates;
    let _: fmi3GetContinuousStateDerivativesTYPE = fmi3GetContinuousStateDerivatives;
    let _: fmi3GetEventIndicatorsTYPE = fmi3GetEventIndicators;
    let _: fmi3GetContinuousStatesTYPE = fmi3GetContinuousStates;
    let _: fmi3GetNominalsOfContinuousStatesTYPE = fmi3GetNominalsOfContinuousStates;
    let _: fmi3GetNumberOfEventIndicatorsTYPE = fmi3GetNumberOfEventIndicators;
    let _: fmi3GetNumberOfContinuousStatesTYPE = fmi3GetNumberOfContinuousStates;
    let _: fmi3EnterStepModeTYPE = fmi3EnterStepMode;
    let _: fmi3GetOutputDerivativesTYPE = fmi3GetOutputDerivatives;
    let _: fmi3DoStepTYPE = fmi3DoStep;
    let _: fmi3ActivateModelPartitionTYPE = fmi3ActivateModelPartition;
};

#[cfg(test)]
mod tests {
    //! The FMI 3.0 ABI exercised directly (the rlib holds the functions the cdylib exports),
    //! mirroring the FMI 2.0 tests of `crate::ffi`.
    use super::*;
    use crate::abi::{live_counts, states_owned_by};
    use crate::export::{prepare, Settings};
    use std::ffi::CStr;
    use std::sync::Mutex as StdMutex;

    static LOG: StdMutex<Vec<(String, Fmi3Status, String)>> = StdMutex::new(Vec::new());

    /// `env` is the instance's name (a NUL-terminated string the test keeps alive).
    extern "C" fn record(env: *mut c_void, status: Fmi3Status, _cat: Fmi3String, msg: Fmi3String) {
        // SAFETY: env is a C string of the test, msg a NUL-terminated string of the FMU.
        let (n, m) = unsafe { (opt_str(env as *const c_char).unwrap_or_default(), opt_str(msg).unwrap_or_default()) };
        LOG.lock().unwrap().push((n, status, m));
    }

    fn logged(instance: &str) -> Vec<String> {
        LOG.lock().unwrap().iter().filter(|(n, _, _)| n == instance).map(|(_, _, m)| m.clone()).collect()
    }

    fn has(instance: &str, what: &str) -> bool {
        logged(instance).iter().any(|m| m.contains(what))
    }

    struct Fmu {
        _dir: tempfile::TempDir,
        res: CString,
        token: CString,
    }

    fn fmu(kind: &str, s: Settings) -> Fmu {
        let p = prepare(kind, &s).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let res = dir.path().join("resources");
        p.write_resources(&res).unwrap();
        Fmu {
            res: CString::new(format!("{}/", res.display())).unwrap(),
            token: CString::new(p.cfg.guid.clone()).unwrap(),
            _dir: dir,
        }
    }

    fn name(n: &str) -> &'static CStr {
        Box::leak(CString::new(n).unwrap().into_boxed_c_str())
    }

    unsafe fn inst_with(f: &Fmu, n: &'static CStr, token: &CStr, event_mode: bool) -> Fmi3Instance {
        fmi3InstantiateCoSimulation(
            n.as_ptr(),
            token.as_ptr(),
            f.res.as_ptr(),
            0,
            0,
            event_mode as u8,
            0,
            std::ptr::null(),
            0,
            n.as_ptr() as *mut c_void,
            Some(record),
            None,
        )
    }

    unsafe fn inst(f: &Fmu, n: &'static CStr) -> Fmi3Instance {
        let c = inst_with(f, n, &f.token, false);
        assert!(!c.is_null(), "{:?}", logged(n.to_str().unwrap()));
        c
    }

    unsafe fn init(c: Fmi3Instance) {
        assert_eq!(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi3ExitInitializationMode(c), OK);
    }

    unsafe fn get(c: Fmi3Instance, vr: u32) -> f64 {
        let mut x = f64::NAN;
        assert_eq!(fmi3GetFloat64(c, &vr, 1, &mut x, 1), OK);
        x
    }

    unsafe fn step(c: Fmi3Instance, t: f64, h: f64) -> Fmi3Status {
        let (mut ev, mut term, mut early, mut last) = (1u8, 1u8, 1u8, f64::NAN);
        let s = fmi3DoStep(c, t, h, 1, &mut ev, &mut term, &mut early, &mut last);
        if s == OK {
            assert_eq!((ev, term, early, last), (0, 0, 0, t + h));
        }
        s
    }

    // Saturation: vr 0 lo, 1 hi, 2 u, 3 y (000 bench limit, y = min(max(u, lo), hi)).
    fn sat() -> Fmu {
        fmu("Saturation", Settings::new().set("lo", -1.0).set("hi", 2.0))
    }

    #[test]
    fn lifecycle_get_set_reset_and_baked_values() {
        let f = sat();
        // SAFETY: every pointer passed is null (with length 0, or refused by the slice checks) or points to a
        // live local or buffer of the announced length; names and tokens are NUL-terminated `CStr`s of this test.
        // `fmi3GetVersion` returns a static C string.
        unsafe {
            let c = inst(&f, name("s3_life"));
            init(c);
            assert_eq!(get(c, 1), 2.0, "baked hi");
            assert_eq!(fmi3SetFloat64(c, &2, 1, &5.0, 1), OK);
            assert_eq!(get(c, 3), 2.0);
            assert_eq!(fmi3SetFloat64(c, &2, 1, &-0.5, 1), OK);
            assert_eq!(get(c, 3), -0.5);
            assert_eq!(step(c, 0.0, 0.1), OK);
            let mut two = [0.0; 2];
            assert_eq!(fmi3GetFloat64(c, [1, 3].as_ptr(), 2, two.as_mut_ptr(), 2), OK);
            assert_eq!(two, [2.0, -0.5]);
            assert_eq!(fmi3Terminate(c), OK);
            assert_eq!(fmi3Reset(c), OK);
            init(c);
            assert_eq!(get(c, 1), 2.0, "reset re-applies the baked values");
            assert_eq!(fmi3GetFloat32(c, std::ptr::null(), 0, std::ptr::null_mut(), 0), OK, "no values asked");
            assert_eq!(step(c, 0.0, 0.25), OK);
            let time = prepare("Saturation", &Settings::new()).unwrap().spec.vars.len() as u32;
            let mut ty = [0.0; 2];
            assert_eq!(fmi3GetFloat64(c, [time, 3].as_ptr(), 2, ty.as_mut_ptr(), 2), OK, "time and y");
            assert_eq!(ty, [0.25, 0.0], "u is back at its start value 0 after the reset");
            assert_eq!(fmi3SetFloat64(c, &time, 1, &1.0, 1), ERROR, "time is read-only");
            assert!(has("s3_life", "independent variable time"), "{:?}", logged("s3_life"));
            assert_eq!(fmi3Reset(c), OK);
            fmi3FreeInstance(c);
            assert_eq!(CStr::from_ptr(fmi3GetVersion()).to_str().unwrap(), "3.0");
        }
    }

    #[test]
    fn illegal_sequences_bad_pointers_and_bad_values_are_errors_with_messages() {
        let f = sat();
        let n = "s3_bad";
        // SAFETY: the freed `c` and the never-issued `0x1000` are looked up in the instance registry
        // and refused before any dereference (the freed one unless an instance another test thread creates
        // meanwhile reuses its address); every other pointer is null (refused by the slice checks) or
        // points to a live local of the announced length.
        unsafe {
            let c = inst(&f, name(n));
            assert_eq!(step(c, 0.0, 0.1), ERROR);
            assert!(has(n, "fmi3DoStep: illegal call sequence: not allowed in state Instantiated"), "{:?}", logged(n));
            assert_eq!(fmi3ExitInitializationMode(c), ERROR, "the Error state allows only get, reset, free");
            assert_eq!(fmi3Reset(c), OK);
            assert_eq!(fmi3Terminate(c), ERROR);
            assert_eq!(fmi3Reset(c), OK);
            let mut x = 0.0;
            assert_eq!(fmi3GetFloat64(c, &3, 1, &mut x, 1), ERROR, "no get in Instantiated");
            assert_eq!(fmi3Reset(c), OK);
            init(c);
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                assert_eq!(fmi3SetFloat64(c, &2, 1, &bad, 1), ERROR);
                assert_eq!(fmi3Reset(c), OK);
                init(c);
            }
            assert!(has(n, "u = NaN is out of range") && has(n, "u = inf is out of range"), "{:?}", logged(n));
            assert_eq!(fmi3GetFloat64(c, std::ptr::null(), 1, &mut x, 1), ERROR);
            assert!(has(n, "valueReferences is a null pointer"));
            assert_eq!(fmi3Reset(c), OK);
            init(c);
            assert_eq!(fmi3GetFloat64(c, &3, 1, std::ptr::null_mut(), 1), ERROR);
            assert!(has(n, "values is a null pointer"));
            assert_eq!(fmi3Reset(c), OK);
            init(c);
            assert_eq!(fmi3GetFloat64(c, &99, 1, &mut x, 1), ERROR);
            assert!(has(n, "unknown value reference 99"), "{:?}", logged(n));
            assert_eq!(fmi3Reset(c), OK);
            init(c);
            assert_eq!(fmi3GetFloat64(c, &3, 1, [0.0; 2].as_mut_ptr(), 2), ERROR);
            assert!(has(n, "nValues = 2, but the 1 value references given hold 1 values"), "{:?}", logged(n));
            assert_eq!(fmi3Reset(c), OK);
            init(c);
            let mut i = 0i32;
            assert_eq!(fmi3GetInt32(c, &3, 1, &mut i, 1), ERROR, "a Float64 read as Int32");
            assert_eq!(fmi3Reset(c), OK);
            init(c);
            assert_eq!(fmi3GetInt64(c, &3, 1, std::ptr::null_mut(), 1), ERROR);
            assert!(has(n, "value reference 3 is not a Int64 variable"), "{:?}", logged(n));
            assert_eq!(fmi3Reset(c), OK);
            init(c);
            assert_eq!(step(c, 3.0, 0.1), ERROR, "wrong communication point");
            assert!(has(n, "currentCommunicationPoint = 3"));
            for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
                assert_eq!(fmi3Reset(c), OK);
                init(c);
                assert_eq!(step(c, 0.0, h), ERROR, "h = {h}");
            }
            assert!(has(n, "communicationStepSize = NaN must be finite and > 0"), "{:?}", logged(n));
            assert_eq!(fmi3Reset(c), OK);
            init(c);
            assert_eq!(step(c, f64::NAN, 0.1), ERROR);
            for (status, what) in [
                (fmi3EnterEventMode(c), "no Event Mode"),
                (fmi3EnterStepMode(c), "fmi3EnterStepMode: illegal call sequence"),
                (fmi3EnterConfigurationMode(c), "no structural parameters"),
                (fmi3UpdateDiscreteStates(c, &mut 0, &mut 0, &mut 0, &mut 0, &mut 0, &mut 0.0), "no Event Mode"),
                (fmi3GetShiftDecimal(c, &0, 1, &mut 0.0), "no clocks"),
                (
                    fmi3GetDirectionalDerivative(c, &3, 1, &2, 1, &1.0, 1, &mut 0.0, 1),
                    "providesDirectionalDerivatives is not set",
                ),
                (fmi3GetOutputDerivatives(c, &3, 1, &1, &mut 0.0, 1), "maxOutputDerivativeOrder = 0"),
                (fmi3GetNumberOfVariableDependencies(c, 3, &mut 0), "ModelStructure"),
                (fmi3SetTime(c, 1.0), "Model Exchange only"),
                (fmi3ActivateModelPartition(c, 0, 1.0), "Scheduled Execution only"),
            ] {
                assert_eq!(status, ERROR, "{what}");
                assert!(has(n, what), "{what}: {:?}", logged(n));
                assert_eq!(fmi3Reset(c), OK);
                init(c);
            }
            assert_eq!(step(c, 0.0, 0.1), OK, "usable again after errors and resets");
            fmi3FreeInstance(c);
            assert_eq!(step(c, 0.1, 0.1), ERROR, "a freed instance is detected");
            assert_eq!(step(std::ptr::null_mut(), 0.0, 0.1), ERROR);
            assert_eq!(step(0x1000 as Fmi3Instance, 0.0, 0.1), ERROR);
            fmi3FreeInstance(std::ptr::null_mut());
            fmi3FreeInstance(0x1000 as Fmi3Instance);
        }
    }

    #[test]
    fn an_fmi2_instance_is_not_an_fmi3_instance_and_vice_versa() {
        let f = sat();
        // SAFETY: `c` is a live FMI 3.0 instance; the FMI 2.0 functions find it in the registry as
        // an FMI 3.0 instance and refuse it without dereferencing it.
        unsafe {
            let c = inst(&f, name("s3_cross"));
            assert_eq!(crate::ffi::fmi2Reset(c), ERROR, "FMI 2.0 function on an FMI 3.0 instance");
            crate::ffi::fmi2FreeInstance(c); // refused: not an FMI 2.0 instance
            assert_eq!(fmi3Reset(c), OK, "still alive");
            fmi3FreeInstance(c);
        }
    }

    #[test]
    fn instantiate_rejects_wrong_token_event_mode_intermediate_update_and_paths() {
        let f = sat();
        let n = name("s3_inst");
        let s = "s3_inst";
        // SAFETY: the strings are NUL-terminated (`name` leaks them for the process); `&vr` points
        // to the one value reference announced; null pointers are announced with length 0 or refused.
        unsafe {
            assert!(inst_with(&f, n, c"{wrong}", false).is_null());
            assert!(has(s, "instantiationToken mismatch: the importer passed {wrong}"), "{:?}", logged(s));
            assert!(inst_with(&f, n, &f.token, true).is_null());
            assert!(has(s, "eventModeUsed = true"));
            let vr = 3u32;
            let c = fmi3InstantiateCoSimulation(
                n.as_ptr(),
                f.token.as_ptr(),
                f.res.as_ptr(),
                0,
                0,
                0,
                0,
                &vr,
                1,
                n.as_ptr() as *mut c_void,
                Some(record),
                None,
            );
            assert!(c.is_null());
            assert!(has(s, "requiredIntermediateVariables = [3]"));
            for (path, why) in [(c"relative/res/", "not an absolute path"), (c"/nonexistent/res/", "cannot read")] {
                let c = fmi3InstantiateCoSimulation(
                    n.as_ptr(),
                    f.token.as_ptr(),
                    path.as_ptr(),
                    0,
                    0,
                    0,
                    0,
                    std::ptr::null(),
                    0,
                    n.as_ptr() as *mut c_void,
                    Some(record),
                    None,
                );
                assert!(c.is_null());
                assert!(has(s, why), "{why}: {:?}", logged(s));
            }
            let c = fmi3InstantiateCoSimulation(
                n.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0,
                0,
                0,
                0,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                None,
                None,
            );
            assert!(c.is_null(), "null token and path, no logger: no crash");
            let me = fmi3InstantiateModelExchange(
                n.as_ptr(),
                f.token.as_ptr(),
                f.res.as_ptr(),
                0,
                0,
                n.as_ptr() as *mut c_void,
                Some(record),
            );
            assert!(me.is_null());
            assert!(has(s, "no Model Exchange interface"));
        }
    }

    #[test]
    fn a_panic_inside_an_entry_point_becomes_an_error_and_the_error_state() {
        let f = sat();
        // SAFETY: `c` is a live instance of this test until `fmi3FreeInstance`.
        unsafe {
            let c = inst(&f, name("s3_panic"));
            let r = call(c, "fmi3Test", API, mask3::RESET, |_| -> Result<Fmi3Status, String> { panic!("boom") });
            assert_eq!(r, ERROR);
            assert!(has("s3_panic", "fmi3Test: internal panic: boom"));
            assert_eq!(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), ERROR, "Error state after the panic");
            assert_eq!(fmi3Reset(c), OK);
            init(c);
            fmi3FreeInstance(c);
        }
    }

    /// A 4-mass chain: `tau_m` drives it; arrays `w` (4 speeds) and `J` (4 inertias).
    #[test]
    fn arrays_are_read_and_written_whole_and_states_round_trip_bit_for_bit() {
        let f = fmu("NMassChain", Settings::new().arg("n", torsion_blocks::Arg::Num(4.0)));
        let spec = prepare("NMassChain", &Settings::new().arg("n", torsion_blocks::Arg::Num(4.0))).unwrap().spec;
        let vr = |n: &str| spec.vr(n).unwrap();
        let (tau, w, j) = (vr("tau_m"), vr("w1"), vr("J1"));
        // SAFETY: `c` is a live instance of the test; the value buffers hold the `nValues` announced.
        let drive = |c: Fmi3Instance, k0: usize, k1: usize, out: &mut Vec<[f64; 4]>| unsafe {
            for k in k0..k1 {
                assert_eq!(fmi3SetFloat64(c, &tau, 1, &(k as f64 * 0.3).sin(), 1), OK);
                assert_eq!(step(c, k as f64 * 1e-3, 1e-3), OK);
                let mut y = [0.0; 4];
                assert_eq!(fmi3GetFloat64(c, &w, 1, y.as_mut_ptr(), 4), OK);
                out.push(y);
            }
        };
        // SAFETY: the value buffers hold at least the `nValues` announced;
        // FMU-state pointers are ones the FMU handed out or the never-issued `0x2000`, which the
        // state registry refuses before any dereference.
        unsafe {
            let a = inst(&f, name("c3_a"));
            let b = inst(&f, name("c3_b"));
            let js = [1e-3, 2e-3, 3e-3, 4e-3];
            assert_eq!(fmi3SetFloat64(a, &j, 1, js.as_ptr(), 4), OK);
            assert_eq!(fmi3SetFloat64(a, &(j + 1), 1, js.as_ptr(), 1), ERROR, "an element has no value reference");
            assert!(has("c3_a", "element 2 of the array"), "{:?}", logged("c3_a"));
            assert_eq!(fmi3Reset(a), OK);
            assert_eq!(fmi3SetFloat64(a, &j, 1, js.as_ptr(), 4), OK);
            init(a);
            assert_eq!(fmi3SetFloat64(b, &j, 1, js.as_ptr(), 4), OK);
            init(b);
            let mut back = [0.0; 4];
            assert_eq!(fmi3GetFloat64(a, &j, 1, back.as_mut_ptr(), 4), OK);
            assert_eq!(back, js);
            let mut ya = Vec::new();
            drive(a, 0, 50, &mut ya);
            let mut s: Fmi3FmuState = std::ptr::null_mut();
            assert_eq!(fmi3GetFMUState(a, &mut s), OK);
            let mut n = 0usize;
            assert_eq!(fmi3SerializedFMUStateSize(a, s, &mut n), OK);
            let mut bytes = vec![0u8; n];
            assert_eq!(fmi3SerializeFMUState(a, s, bytes.as_mut_ptr(), n), OK);
            drive(a, 50, 100, &mut ya);
            let mut s2: Fmi3FmuState = std::ptr::null_mut();
            assert_eq!(fmi3DeserializeFMUState(b, bytes.as_ptr(), n, &mut s2), OK);
            assert_eq!(fmi3SetFMUState(b, s2), OK);
            let mut yb = Vec::new();
            drive(b, 50, 100, &mut yb);
            assert_eq!(&ya[50..], &yb[..], "deserialized continuation equals the uninterrupted run bit for bit");
            assert!(ya[99].iter().all(|&x| x != 0.0), "every mass moves: {:?}", ya[99]);
            assert_eq!(fmi3SetFMUState(a, s), OK);
            let mut yr = Vec::new();
            drive(a, 50, 100, &mut yr);
            assert_eq!(yr, yb, "in-memory roll-back");
            assert_eq!(fmi3FreeFMUState(a, &mut s), OK);
            assert!(s.is_null());
            assert_eq!(fmi3FreeFMUState(b, &mut s2), OK);
            let junk = b"{not a state}";
            assert_eq!(fmi3DeserializeFMUState(b, junk.as_ptr(), junk.len(), &mut s2), ERROR);
            assert!(has("c3_b", "not a serialized torsion FMU state"));
            assert_eq!(fmi3SetFMUState(a, 0x2000 as Fmi3FmuState), ERROR);
            fmi3FreeInstance(a);
            fmi3FreeInstance(b);
        }
    }

    /// FMU states the importer never frees are freed with their instance; 1000
    /// instantiate/free cycles leave no instance or state behind.
    #[test]
    fn states_are_freed_with_their_instance_and_cycles_do_not_leak() {
        let f = fmu("TwoMass", Settings::new());
        // SAFETY: every instance is used only until its `fmi3FreeInstance`; `states_owned_by` only
        // compares addresses, so it may see the freed `c`; the state slots are live locals.
        unsafe {
            let c = inst(&f, name("tm3_leak"));
            init(c);
            for _ in 0..20_000 {
                let mut s: Fmi3FmuState = std::ptr::null_mut();
                assert_eq!(fmi3GetFMUState(c, &mut s), OK);
            }
            assert_eq!(states_owned_by(c), 20_000);
            fmi3FreeInstance(c);
            assert_eq!(states_owned_by(c), 0, "the 20000 states went with their instance");
            let before = live_counts();
            for _ in 0..1000 {
                let c = inst(&f, name("tm3_cycle"));
                init(c);
                let mut s: Fmi3FmuState = std::ptr::null_mut();
                assert_eq!(fmi3GetFMUState(c, &mut s), OK);
                assert_eq!(step(c, 0.0, 1e-3), OK);
                fmi3FreeInstance(c);
            }
            // other tests run in parallel threads: compare only this test's own instances
            assert!(live_counts().0 <= before.0 + 8, "{:?} → {:?}", before, live_counts());
        }
    }

    /// Serialized state of `c` (after `k` steps of TwoMass driven by a torque).
    unsafe fn serialized(c: Fmi3Instance) -> Vec<u8> {
        let mut s: Fmi3FmuState = std::ptr::null_mut();
        assert_eq!(fmi3GetFMUState(c, &mut s), OK);
        let mut n = 0usize;
        assert_eq!(fmi3SerializedFMUStateSize(c, s, &mut n), OK);
        let mut bytes = vec![0u8; n];
        assert_eq!(fmi3SerializeFMUState(c, s, bytes.as_mut_ptr(), n), OK);
        assert_eq!(fmi3FreeFMUState(c, &mut s), OK);
        bytes
    }

    unsafe fn deserialize(c: Fmi3Instance, bytes: &[u8]) -> Fmi3Status {
        let mut s: Fmi3FmuState = std::ptr::null_mut();
        let r = fmi3DeserializeFMUState(c, bytes.as_ptr(), bytes.len(), &mut s);
        if r == OK {
            assert_eq!(fmi3SetFMUState(c, s), OK);
            assert_eq!(fmi3FreeFMUState(c, &mut s), OK);
        }
        r
    }

    /// Issue 14, class 4: a deserialized state is checked before anything is restored.
    #[test]
    fn deserialization_checks_ranges_kind_version_and_checksum() {
        let spec = prepare("TwoMass", &Settings::new()).unwrap().spec;
        let (jm, ks, w_m) = (spec.vr("Jm").unwrap() as usize, spec.vr("Ks").unwrap() as usize, spec.vr("w_m").unwrap());
        let f = fmu("TwoMass", Settings::new());
        let other = sat();
        let n = "tm3_state";
        // SAFETY: the byte buffers have the lengths passed and outlive the calls; instances are used only
        // until their `fmi3FreeInstance`.
        unsafe {
            let c = inst(&f, name(n));
            init(c);
            for k in 0..20 {
                assert_eq!(fmi3SetFloat64(c, &10, 1, &0.5, 1), OK);
                assert_eq!(step(c, k as f64 * 1e-3, 1e-3), OK);
            }
            let good = serialized(c);
            let w_before = get(c, w_m);
            let edit = |f: &dyn Fn(&mut serde_json::Value)| {
                let mut v: serde_json::Value = serde_json::from_slice(&good).unwrap();
                f(&mut v);
                crate::fmustate::reseal(&mut v)
            };
            let nvals = format!("holds {} values", spec.vars.len() + 1);
            let cases: Vec<(Vec<u8>, &str)> = vec![
                (edit(&|v| v["values"][jm] = (-1.0f64).to_bits().into()), "Jm = -1, which is out of range"),
                (edit(&|v| v["values"][ks] = 0.0f64.to_bits().into()), "Ks = 0, which is out of range"),
                (edit(&|v| v["values"][w_m as usize] = f64::NAN.to_bits().into()), "w_m = NaN"),
                (edit(&|v| v["internal"][0] = f64::INFINITY.to_bits().into()), "internal block state 0 is inf"),
                (edit(&|v| v["kind"] = "Saturation".into()), "saved by an FMU of kind Saturation"),
                (edit(&|v| v["guid"] = "{other}".into()), "another TwoMass FMU with other baked settings"),
                (edit(&|v| v["fmi"] = 2.into()), "saved by an FMI 2.0 instance; this is an FMI 3.0 instance"),
                (edit(&|v| v["fmi"] = 4.into()), "FMI version 4 is not supported"),
                (edit(&|v| v["time"] = (-1.0f64).to_bits().into()), "before its start time"),
                (edit(&|v| v["state"] = "Instantiated".into()), "inconsistent: slave state Instantiated"),
                (edit(&|v| v["values"].as_array_mut().unwrap().push(0.into())), &nvals),
                (
                    String::from_utf8(good.clone()).unwrap().replacen("\"values\":[", "\"values\":[1", 1).into_bytes(),
                    "checksum",
                ),
                (b"garbage".to_vec(), "not a serialized torsion FMU state"),
            ];
            for (bytes, want) in &cases {
                assert_eq!(deserialize(c, bytes), ERROR, "{want}");
                let last = logged(n).pop().unwrap_or_default();
                assert!(last.contains("fmi3DeserializeFMUState") && last.contains(want), "{want}: {last}");
                assert_eq!(fmi3Reset(c), OK);
            }
            // a Saturation state (another kind, another FMU) is refused with the cause
            let s = inst(&other, name("s3_other"));
            init(s);
            let foreign = serialized(s);
            assert_eq!(deserialize(c, &foreign), ERROR);
            assert!(logged(n).pop().unwrap().contains("saved by an FMU of kind Saturation"));
            fmi3FreeInstance(s);
            // the untouched state still restores, bit for bit
            assert_eq!(deserialize(c, &good), OK);
            assert_eq!(get(c, w_m).to_bits(), w_before.to_bits());
            fmi3FreeInstance(c);
        }
    }
}
