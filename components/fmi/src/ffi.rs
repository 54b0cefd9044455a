//! The FMI 2.0 C ABI: all 34 FMI 2.0 Co-Simulation functions. Together with
//! [`crate::abi`] (the shared checked helpers: pointer registries, slices, C
//! strings, `catch_unwind`) and [`crate::ffi3`] this is the only `unsafe` code
//! of the crate; everything else is [`crate::slave::Slave`].
//!
//! Every entry point runs its body inside `catch_unwind` ([`crate::abi::call`]):
//! a panic is logged through the importer's logger and answered with
//! `fmi2Error`, and the instance enters the `Error` state (reset or free it).
//! Every function first checks the allowed-state mask ([`crate::slave::mask`]);
//! an illegal call sequence returns `fmi2Error` with a log message.
//!
//! # Safety
//!
//! Every entry point has the FMI 2.0 contract. A pointer with an announced length `n` is null or
//! points to `n` elements valid for the call (null with `n > 0`, misalignment and
//! `n >` [`crate::abi::MAX_LEN`] are refused); strings are null or NUL-terminated; `functions` of
//! [`fmi2Instantiate`] is null or points to callbacks whose logger accepts `componentEnvironment`
//! for the life of the instance; calls on one instance do not overlap. Instance and FMU-state
//! pointers may be anything: they are looked up in registries, and only those this library handed
//! out and has not freed are used (an address freed and handed out again is the new object).
#![allow(unsafe_code)]
// an FMI C ABI module: each unsafe block carries a `// SAFETY:` comment
// FMI names; the entry points share the contract of the module's "Safety" section.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use crate::abi::{call, emit, opt_str, panic_text, register, slice_in, slice_out, Component, Sink};
pub use crate::abi::{DISCARD, ERROR, FATAL, OK, WARNING};
use crate::slave::{mask, FmiVersion, Slave};
use std::ffi::{c_char, c_int, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// `fmi2Component`: an instance pointer from [`fmi2Instantiate`], looked up in a registry on every call.
pub type Fmi2Component = *mut c_void;
/// `fmi2FMUstate`: an FMU-state pointer from [`fmi2GetFMUstate`] or [`fmi2DeSerializeFMUstate`], looked up likewise.
pub type Fmi2FmuState = *mut c_void;
/// `fmi2Status` ([`OK`] ... [`FATAL`]).
pub type Fmi2Status = c_int;
/// `fmi2Boolean` (C `int`; any non-zero value is true, written as 1).
pub type Fmi2Boolean = c_int;
/// `fmi2String`: a NUL-terminated C string.
pub type Fmi2String = *const c_char;

const CO_SIMULATION: c_int = 1;
const LAST_SUCCESSFUL_TIME: c_int = 2;
const TERMINATED_KIND: c_int = 3;
const API: FmiVersion = FmiVersion::Fmi2;
/// Build tag: crate version and the hash of every source file the binary is
/// compiled from (`build.rs`). The exporter packs only a binary containing
/// these bytes ([`crate::binary::check`]); `fmi2Instantiate` and
/// `fmi3InstantiateCoSimulation` log it.
pub const BUILD_TAG: &str =
    concat!("torsion-fmi-build:", env!("CARGO_PKG_VERSION"), ":", env!("TORSION_FMI_SOURCE_HASH"), ";");

/// `fmi2CallbackLogger`.
pub type Logger = crate::abi::Logger2;

/// `fmi2CallbackFunctions`.
pub use torsion_fmi_schema::c::fmi2CallbackFunctions as CallbackFunctions;

// ───────────────────────── inquire platform and version ─────────────────────────

/// `fmi2GetTypesPlatform` (FMI 2.0.4 §2.1.4): `"default"`.
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion` (FMI 2.0.4 §2.1.4): `"2.0"`.
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2SetDebugLogging` (FMI 2.0.4 §2.1.5): `loggingOn` switches the `logAll` trace of every call;
/// each of the `n` categories must be `logStatusError` or `logAll` (else Error). Categories do not filter.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    call(c, "fmi2SetDebugLogging", API, mask::SET_DEBUG_LOGGING, |comp| {
        let cats = slice_in(categories, n, "categories")?;
        // SAFETY: each of the `n` category names is null or NUL-terminated (the FMI contract).
        unsafe { crate::abi::check_categories("fmi2SetDebugLogging", cats) }?;
        comp.slave.logging_on = logging_on != 0;
        Ok(OK)
    })
}

// ───────────────────────── creation and destruction ─────────────────────────

/// `fmi2Instantiate` (FMI 2.0.4 §2.1.5): Co-Simulation only (`fmuType` 1); builds the block from
/// `resources/torsion.json` under the `file:` URI `fmuResourceLocation` after checking `fmuGUID`.
/// Null on failure, with the reason sent to the logger (to stderr if `functions` is null).
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: c_int,
    guid: Fmi2String,
    resource_location: Fmi2String,
    functions: *const CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    if functions.is_null() {
        eprintln!("torsion-fmi: fmi2Instantiate: the callback functions pointer is null");
        return std::ptr::null_mut();
    }
    // SAFETY: non-null pointer to the importer's fmi2CallbackFunctions; copied, not kept.
    let (logger, env) = ((*functions).logger, (*functions).componentEnvironment);
    let name = opt_str(instance_name).unwrap_or_default();
    let cname = CString::new(name.replace('\0', " ")).unwrap_or_default();
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<Slave, String> {
        if name.is_empty() {
            return Err("fmi2Instantiate: instanceName is null or empty".into());
        }
        if fmu_type != CO_SIMULATION {
            return Err(format!(
                "fmi2Instantiate: fmuType = {fmu_type}, but this FMU supports only fmi2CoSimulation (1)"
            ));
        }
        // SAFETY: NUL-terminated strings from the importer (or null, handled).
        let guid = unsafe { opt_str(guid) }.ok_or("fmi2Instantiate: fmuGUID is null")?;
        // SAFETY: as `fmuGUID`.
        let loc = unsafe { opt_str(resource_location) }
            .ok_or("fmi2Instantiate: fmuResourceLocation is null; this FMU needs its resources/torsion.json")?;
        let dir = crate::uri::file_uri_to_path(&loc)?;
        Slave::from_resources(API, &name, &guid, &dir, logging_on != 0).map_err(|e| format!("fmi2Instantiate: {e}"))
    }));
    let sink = Sink::Fmi2(logger);
    let msg = match r {
        Ok(Ok(slave)) => {
            // SAFETY: `logger` and `componentEnvironment` are the importer's, from `functions`.
            let comp = unsafe { Component::new(cname, sink, env, slave) };
            if logging_on != 0 {
                let s = &comp.slave;
                comp.log(OK, "logAll", &format!("fmi2Instantiate: {} ({}), {BUILD_TAG}", s.cfg.kind, s.cfg.guid));
            }
            return register(comp);
        }
        Ok(Err(m)) => m,
        Err(p) => format!("fmi2Instantiate: internal panic: {}", panic_text(p.as_ref())),
    };
    emit(sink, env, &cname, ERROR, "logStatusError", &msg);
    std::ptr::null_mut()
}

/// `fmi2FreeInstance` (FMI 2.0.4 §2.1.5): frees the instance and every FMU state it created that the
/// importer has not freed. Null is a no-op; a pointer this library did not hand out is reported on stderr.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    crate::abi::free_instance(c, "fmi2FreeInstance", API)
}

// ───────────────────────── initialization, termination, reset ─────────────────────────

/// `fmi2SetupExperiment` (FMI 2.0.4 §2.1.6): a finite `startTime` and, if defined, a finite `stopTime >= startTime`;
/// the tolerance is ignored.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: Fmi2Boolean,
    stop_time: f64,
) -> Fmi2Status {
    call(c, "fmi2SetupExperiment", API, mask::SETUP_EXPERIMENT, |comp| {
        comp.slave.setup_experiment(
            "fmi2SetupExperiment",
            start_time,
            (stop_time_defined != 0).then_some(stop_time),
        )?;
        Ok(OK)
    })
}

/// `fmi2EnterInitializationMode` (FMI 2.0.4 §2.1.6): the block enters initialization at `startTime`.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    call(c, "fmi2EnterInitializationMode", API, mask::ENTER_INITIALIZATION_MODE, |comp| {
        comp.slave.enter_initialization().map(|_| OK)
    })
}

/// `fmi2ExitInitializationMode` (FMI 2.0.4 §2.1.6): to `StepComplete`, ready for [`fmi2DoStep`].
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    call(c, "fmi2ExitInitializationMode", API, mask::EXIT_INITIALIZATION_MODE, |comp| {
        comp.slave.exit_initialization().map(|_| OK)
    })
}

/// `fmi2Terminate` (FMI 2.0.4 §2.1.6).
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    call(c, "fmi2Terminate", API, mask::TERMINATE, |comp| comp.slave.terminate().map(|_| OK))
}

/// `fmi2Reset` (FMI 2.0.4 §2.1.6): back to `Instantiated` with the baked values re-applied; allowed in every state.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    call(c, "fmi2Reset", API, mask::RESET, |comp| comp.slave.reset().map(|_| OK))
}

// ───────────────────────── get and set values ─────────────────────────

/// `fmi2GetReal` (FMI 2.0.4 §2.1.7): `n` values by value reference.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(c: Fmi2Component, vr: *const u32, n: usize, value: *mut f64) -> Fmi2Status {
    call(c, "fmi2GetReal", API, mask::GET, |comp| {
        comp.slave.get_real(slice_in(vr, n, "vr")?, slice_out(value, n, "value")?).map(|_| OK)
    })
}

/// `fmi2GetInteger` (FMI 2.0.4 §2.1.7).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(c: Fmi2Component, vr: *const u32, n: usize, value: *mut c_int) -> Fmi2Status {
    call(c, "fmi2GetInteger", API, mask::GET, |comp| {
        comp.slave.get_integer(slice_in(vr, n, "vr")?, slice_out(value, n, "value")?).map(|_| OK)
    })
}

/// `fmi2GetBoolean` (FMI 2.0.4 §2.1.7): written as 0 / 1.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    call(c, "fmi2GetBoolean", API, mask::GET, |comp| {
        let vrs = slice_in(vr, n, "vr")?;
        let out = slice_out(value, n, "value")?;
        with_bools(n, |b| {
            comp.slave.get_boolean(vrs, b)?;
            for (o, &x) in out.iter_mut().zip(&*b) {
                *o = x as Fmi2Boolean;
            }
            Ok(OK)
        })
    })
}

/// Run `f` on a `false`-filled buffer of `n` booleans: on the stack for up to 32 (no allocation per call).
fn with_bools<R>(n: usize, f: impl FnOnce(&mut [bool]) -> R) -> R {
    if n <= 32 {
        f(&mut [false; 32][..n])
    } else {
        f(&mut vec![false; n])
    }
}

/// `fmi2GetString` (FMI 2.0.4 §2.1.7): the FMU has no String variables, so any value reference is Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    call(c, "fmi2GetString", API, mask::GET, |comp| {
        comp.slave.none_of_type("fmi2GetString", "String", slice_in(vr, n, "vr")?).map(|_| OK)
    })
}

/// `fmi2SetReal` (FMI 2.0.4 §2.1.7): a non-finite or out-of-range value, or a variable not settable in
/// the current state, is Error naming the variable.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(c: Fmi2Component, vr: *const u32, n: usize, value: *const f64) -> Fmi2Status {
    call(c, "fmi2SetReal", API, mask::SET_REAL, |comp| {
        comp.slave.set_real(slice_in(vr, n, "vr")?, slice_in(value, n, "value")?).map(|_| OK)
    })
}

/// `fmi2SetInteger` (FMI 2.0.4 §2.1.7): range and causality checked as in [`fmi2SetReal`].
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(c: Fmi2Component, vr: *const u32, n: usize, value: *const c_int) -> Fmi2Status {
    call(c, "fmi2SetInteger", API, mask::SET_INTEGER, |comp| {
        comp.slave.set_integer(slice_in(vr, n, "vr")?, slice_in(value, n, "value")?).map(|_| OK)
    })
}

/// `fmi2SetBoolean` (FMI 2.0.4 §2.1.7): any non-zero value is true; causality checked as in [`fmi2SetReal`].
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    value: *const Fmi2Boolean,
) -> Fmi2Status {
    call(c, "fmi2SetBoolean", API, mask::SET_INTEGER, |comp| {
        let value = slice_in(value, n, "value")?;
        with_bools(n, |b| {
            for (o, &x) in b.iter_mut().zip(value) {
                *o = x != 0;
            }
            comp.slave.set_boolean(slice_in(vr, n, "vr")?, b).map(|_| OK)
        })
    })
}

/// `fmi2SetString` (FMI 2.0.4 §2.1.7): the FMU has no String variables, so any value reference is Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    _value: *const Fmi2String,
) -> Fmi2Status {
    call(c, "fmi2SetString", API, mask::SET_INTEGER, |comp| {
        comp.slave.none_of_type("fmi2SetString", "String", slice_in(vr, n, "vr")?).map(|_| OK)
    })
}

// ───────────────────────── FMU state ─────────────────────────

/// `fmi2GetFMUstate` (FMI 2.0.4 §2.1.8): a new state owned by this instance if `*FMUstate` is null,
/// else the state `*FMUstate` is overwritten.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    call(c, "fmi2GetFMUstate", API, mask::FMU_STATE, |comp| crate::abi::get_state(comp, state))
}

/// `fmi2SetFMUstate` (FMI 2.0.4 §2.1.8): restores a state of any instance of this FMU after the checks of
/// [`crate::fmustate::check_against`]; a refused state leaves the instance as it was.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    call(c, "fmi2SetFMUstate", API, mask::FMU_STATE, |comp| crate::abi::set_state("fmi2SetFMUstate", comp, state))
}

/// `fmi2FreeFMUstate` (FMI 2.0.4 §2.1.8): frees `*FMUstate` and sets it to null (null: nothing to free).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    call(c, "fmi2FreeFMUstate", API, mask::FMU_STATE, |_| crate::abi::free_state(state))
}

/// `fmi2SerializedFMUstateSize` (FMI 2.0.4 §2.1.8): the length of the serialized JSON.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    call(c, "fmi2SerializedFMUstateSize", API, mask::FMU_STATE, |_| crate::abi::state_size(state, size))
}

/// `fmi2SerializeFMUstate` (FMI 2.0.4 §2.1.8): the JSON ([`crate::fmustate`]) padded with spaces to `size`;
/// a buffer shorter than [`fmi2SerializedFMUstateSize`] is Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    call(c, "fmi2SerializeFMUstate", API, mask::FMU_STATE, |_| {
        crate::abi::serialize_state("fmi2SerializeFMUstate", state, bytes as *mut u8, size)
    })
}

/// `fmi2DeSerializeFMUstate` (FMI 2.0.4 §2.1.8): parses and checks the bytes against this instance
/// (format, checksum, kind, GUID, ranges: [`crate::fmustate`]) and stores them as [`fmi2GetFMUstate`] does.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    bytes: *const c_char,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    call(c, "fmi2DeSerializeFMUstate", API, mask::FMU_STATE, |comp| {
        crate::abi::deserialize_state("fmi2DeSerializeFMUstate", comp, bytes as *const u8, size, state)
    })
}

// ───────────────────────── unsupported: derivatives ─────────────────────────

/// `fmi2GetDirectionalDerivative` (FMI 2.0.4 §2.1.9): not supported, Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _unknown: *const u32,
    _n_unknown: usize,
    _known: *const u32,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Fmi2Status {
    call(c, "fmi2GetDirectionalDerivative", API, mask::DIRECTIONAL_DERIVATIVE, |_| {
        Err("fmi2GetDirectionalDerivative is not supported (providesDirectionalDerivative is not set)".into())
    })
}

/// `fmi2SetRealInputDerivatives` (FMI 2.0.4 §4.2.1): not supported (inputs are held over a step), Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Fmi2Status {
    call(c, "fmi2SetRealInputDerivatives", API, mask::SET_REAL_INPUT_DERIVATIVES, |_| {
        Err("fmi2SetRealInputDerivatives is not supported (canInterpolateInputs is not set: inputs are held constant over a step)".into())
    })
}

/// `fmi2GetRealOutputDerivatives` (FMI 2.0.4 §4.2.1): not supported, Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Fmi2Status {
    call(c, "fmi2GetRealOutputDerivatives", API, mask::GET_REAL_OUTPUT_DERIVATIVES, |_| {
        Err("fmi2GetRealOutputDerivatives is not supported (maxOutputDerivativeOrder = 0)".into())
    })
}

// ───────────────────────── stepping and status ─────────────────────────

/// `fmi2DoStep` (FMI 2.0.4 §4.2.2): one synchronous step from `currentCommunicationPoint`, which must be
/// the FMU's time, by a finite `communicationStepSize > 0` (for a sampled block: its sample time);
/// `noSetFMUStatePriorToCurrentPoint` is ignored.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(c: Fmi2Component, t: f64, h: f64, _no_set_prior: Fmi2Boolean) -> Fmi2Status {
    call(c, "fmi2DoStep", API, mask::DO_STEP, |comp| comp.slave.do_step("fmi2DoStep", t, h).map(|_| OK))
}

/// `fmi2CancelStep` (FMI 2.0.4 §4.2.2): Error, no step is ever pending.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    call(c, "fmi2CancelStep", API, mask::CANCEL_STEP, |_| {
        Err("fmi2CancelStep: no asynchronous step is ever pending".into())
    })
}

/// `fmi2GetStatus` (FMI 2.0.4 §4.2.3): Error, [`fmi2DoStep`] never returns `fmi2Pending`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: Fmi2Component, _kind: c_int, _value: *mut Fmi2Status) -> Fmi2Status {
    call(c, "fmi2GetStatus", API, mask::GET_STATUS, |_| {
        Err("fmi2GetStatus: fmi2DoStep never returns fmi2Pending, so there is no status to ask for".into())
    })
}

/// `fmi2GetRealStatus` (FMI 2.0.4 §4.2.3): `fmi2LastSuccessfulTime` (the FMU's time); other kinds are Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: Fmi2Component, kind: c_int, value: *mut f64) -> Fmi2Status {
    call(c, "fmi2GetRealStatus", API, mask::GET_STATUS, |comp| {
        if kind != LAST_SUCCESSFUL_TIME {
            return Err(format!("fmi2GetRealStatus: status kind {kind} is not fmi2LastSuccessfulTime (2)"));
        }
        slice_out(value, 1, "value")?[0] = comp.slave.inst.time();
        Ok(OK)
    })
}

/// `fmi2GetIntegerStatus` (FMI 2.0.4 §4.2.3): Error, no integer status is defined.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: Fmi2Component, kind: c_int, _value: *mut c_int) -> Fmi2Status {
    call(c, "fmi2GetIntegerStatus", API, mask::GET_STATUS, |_| {
        Err(format!("fmi2GetIntegerStatus: no integer status (kind {kind}) is defined"))
    })
}

/// `fmi2GetBooleanStatus` (FMI 2.0.4 §4.2.3): `fmi2Terminated`, always false; other kinds are Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: Fmi2Component, kind: c_int, value: *mut Fmi2Boolean) -> Fmi2Status {
    call(c, "fmi2GetBooleanStatus", API, mask::GET_STATUS, |_| {
        if kind != TERMINATED_KIND {
            return Err(format!("fmi2GetBooleanStatus: status kind {kind} is not fmi2Terminated (3)"));
        }
        slice_out(value, 1, "value")?[0] = 0; // the slave never asks to end the simulation
        Ok(OK)
    })
}

/// `fmi2GetStringStatus` (FMI 2.0.4 §4.2.3): Error, [`fmi2DoStep`] never returns `fmi2Pending`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(c: Fmi2Component, kind: c_int, _value: *mut Fmi2String) -> Fmi2Status {
    call(c, "fmi2GetStringStatus", API, mask::GET_STATUS, |_| {
        Err(format!("fmi2GetStringStatus: status kind {kind}: fmi2DoStep never returns fmi2Pending"))
    })
}

/// The 34 FMI 2.0 Co-Simulation function names, in the order of the standard.
pub const FMI2_CS_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

// Every entry point has exactly the C type of its typedef in fmi2FunctionTypes.h: the types of
// `torsion_fmi_schema::c` are checked against the official header (components/fmi-schema/tests/c_headers.rs),
// and an entry point whose signature differs does not compile.
const _: () = {
    use torsion_fmi_schema::c::*;
    let _: fmi2GetTypesPlatformTYPE = fmi2GetTypesPlatform;
    let _: fmi2GetVersionTYPE = fmi2GetVersion;
    let _: fmi2SetDebugLoggingTYPE = fmi2SetDebugLogging;
    let _: fmi2InstantiateTYPE = fmi2Instantiate;
    let _: fmi2FreeInstanceTYPE = fmi2FreeInstance;
    let _: fmi2SetupExperimentTYPE = fmi2SetupExperiment;
    let _: fmi2EnterInitializationModeTYPE = fmi2EnterInitializationMode;
    let _: fmi2ExitInitializationModeTYPE = fmi2ExitInitializationMode;
    let _: fmi2TerminateTYPE = fmi2Terminate;
    let _: fmi2ResetTYPE = fmi2Reset;
    let _: fmi2GetRealTYPE = fmi2GetReal;
    let _: fmi2GetIntegerTYPE = fmi2GetInteger;
    let _: fmi2GetBooleanTYPE = fmi2GetBoolean;
    let _: fmi2GetStringTYPE = fmi2GetString;
    let _: fmi2SetRealTYPE = fmi2SetReal;
    let _: fmi2SetIntegerTYPE = fmi2SetInteger;
    let _: fmi2SetBooleanTYPE = fmi2SetBoolean;
    let _: fmi2SetStringTYPE = fmi2SetString;
    let _: fmi2GetFMUstateTYPE = fmi2GetFMUstate;
    let _: fmi2SetFMUstateTYPE = fmi2SetFMUstate;
    let _: fmi2FreeFMUstateTYPE = fmi2FreeFMUstate;
    let _: fmi2SerializedFMUstateSizeTYPE = fmi2SerializedFMUstateSize;
    let _: fmi2SerializeFMUstateTYPE = fmi2SerializeFMUstate;
    let _: fmi2DeSerializeFMUstateTYPE = fmi2DeSerializeFMUstate;
    let _: fmi2GetDirectionalDerivativeTYPE = fmi2GetDirectionalDerivative;
    let _: fmi2SetRealInputDerivativesTYPE = fmi2SetRealInputDerivatives;
    let _: fmi2GetRealOutputDerivativesTYPE = fmi2GetRealOutputDerivatives;
    let _: fmi2DoStepTYPE = fmi2DoStep;
    let _: fmi2CancelStepTYPE = fmi2CancelStep;
    let _: fmi2GetStatusTYPE = fmi2GetStatus;
    let _: fmi2GetRealStatusTYPE = fmi2GetRealStatus;
    let _: fmi2GetIntegerStatusTYPE = fmi2GetIntegerStatus;
    let _: fmi2GetBooleanStatusTYPE = fmi2GetBooleanStatus;
    let _: fmi2GetStringStatusTYPE = fmi2GetStringStatus;
};

#[cfg(test)]
mod tests {
    //! The ABI exercised directly (the rlib holds the same functions the cdylib exports).
    use super::*;
    use crate::export::{prepare, Settings};
    use std::sync::Mutex as StdMutex;

    static LOG: StdMutex<Vec<(String, Fmi2Status, String)>> = StdMutex::new(Vec::new());

    extern "C" fn record(_env: *mut c_void, name: Fmi2String, status: Fmi2Status, _cat: Fmi2String, msg: Fmi2String) {
        // SAFETY: the FMU passes NUL-terminated strings.
        let (n, m) = unsafe { (opt_str(name).unwrap_or_default(), opt_str(msg).unwrap_or_default()) };
        LOG.lock().unwrap().push((n, status, m.replace("%%", "%")));
    }

    fn logged(instance: &str) -> Vec<(Fmi2Status, String)> {
        LOG.lock().unwrap().iter().filter(|(n, _, _)| n == instance).map(|(_, s, m)| (*s, m.clone())).collect()
    }

    struct Fmu {
        _dir: tempfile::TempDir,
        uri: CString,
        guid: CString,
        callbacks: Box<CallbackFunctions>,
    }

    fn fmu(kind: &str, s: Settings) -> Fmu {
        let p = prepare(kind, &s).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let res = dir.path().join("resources");
        p.write_resources(&res).unwrap();
        // SAFETY: `emit` calls the logger with its five fixed arguments only. Rust's ABI-compatibility
        // rules do not cover calling a non-variadic function through a variadic pointer; the x86-64
        // and AArch64 SysV C ABIs pass those fixed arguments as this callee expects them.
        let logger: Logger = unsafe {
            std::mem::transmute::<extern "C" fn(*mut c_void, Fmi2String, Fmi2Status, Fmi2String, Fmi2String), Logger>(
                record,
            )
        };
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(logger),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        Fmu {
            uri: CString::new(format!("file://{}", res.display())).unwrap(),
            guid: CString::new(p.cfg.guid.clone()).unwrap(),
            _dir: dir,
            callbacks,
        }
    }

    unsafe fn inst(f: &Fmu, name: &str) -> Fmi2Component {
        let n = CString::new(name).unwrap();
        fmi2Instantiate(n.as_ptr(), CO_SIMULATION, f.guid.as_ptr(), f.uri.as_ptr(), &*f.callbacks, 0, 0)
    }

    unsafe fn init(c: Fmi2Component) {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
    }

    unsafe fn get(c: Fmi2Component, vr: u32) -> f64 {
        let mut x = f64::NAN;
        assert_eq!(fmi2GetReal(c, &vr, 1, &mut x), OK);
        x
    }

    // Saturation: vr 0 lo, 1 hi, 2 u, 3 y (000 bench limit, y = min(max(u, lo), hi)).
    fn sat() -> Fmu {
        fmu("Saturation", Settings::new().set("lo", -1.0).set("hi", 2.0))
    }

    #[test]
    fn lifecycle_get_set_and_baked_values() {
        let f = sat();
        // SAFETY: every pointer passed is null (with length 0, or refused by the slice checks) or points to a
        // live local or buffer of the announced length; names, GUID and URI are NUL-terminated `CStr`s of this test.
        unsafe {
            let c = inst(&f, "sat_life");
            assert!(!c.is_null(), "{:?}", logged("sat_life"));
            init(c);
            assert_eq!(get(c, 1), 2.0); // baked hi
            let (u, y) = (2u32, 3u32);
            assert_eq!(fmi2SetReal(c, &u, 1, &5.0), OK);
            assert_eq!(get(c, y), 2.0);
            assert_eq!(fmi2SetReal(c, &u, 1, &-0.5), OK);
            assert_eq!(get(c, y), -0.5);
            assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), OK);
            let mut t = 0.0;
            assert_eq!(fmi2GetRealStatus(c, LAST_SUCCESSFUL_TIME, &mut t), OK);
            assert_eq!(t, 0.1);
            assert_eq!(fmi2Terminate(c), OK);
            assert_eq!(fmi2Reset(c), OK);
            init(c);
            assert_eq!(get(c, 1), 2.0, "reset re-applies the baked values");
            fmi2FreeInstance(c);
        }
    }

    #[test]
    fn illegal_sequences_bad_pointers_and_bad_values_are_errors_with_messages() {
        let f = sat();
        // SAFETY: the freed `c` and the never-issued `0x1000` are looked up in the instance registry
        // and refused before any dereference (the freed one unless an instance another test thread creates
        // meanwhile reuses its address); every other pointer is null (refused by the slice checks) or
        // points to a live local of the announced length.
        unsafe {
            let c = inst(&f, "sat_bad");
            assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), ERROR);
            assert!(logged("sat_bad")
                .iter()
                .any(|(s, m)| *s == ERROR && m.contains("fmi2DoStep: illegal call sequence")));
            assert_eq!(fmi2EnterInitializationMode(c), ERROR, "the Error state allows only get, reset, free");
            assert_eq!(fmi2Reset(c), OK);
            assert_eq!(fmi2Terminate(c), ERROR);
            assert_eq!(fmi2Reset(c), OK);
            init(c);
            let u = 2u32;
            assert_eq!(fmi2SetReal(c, &u, 1, &f64::NAN), ERROR);
            assert!(
                logged("sat_bad").iter().any(|(_, m)| m.contains("u = NaN is out of range")),
                "{:?}",
                logged("sat_bad")
            );
            assert_eq!(fmi2Reset(c), OK);
            init(c);
            assert_eq!(fmi2GetReal(c, std::ptr::null(), 1, std::ptr::null_mut()), ERROR);
            assert!(logged("sat_bad").iter().any(|(_, m)| m.contains("null pointer")));
            assert_eq!(fmi2Reset(c), OK);
            init(c);
            let mut x = 0.0;
            assert_eq!(fmi2GetReal(c, &99, 1, &mut x), ERROR);
            assert!(logged("sat_bad").iter().any(|(_, m)| m.contains("unknown value reference 99")));
            assert_eq!(fmi2Reset(c), OK);
            init(c);
            assert_eq!(fmi2DoStep(c, 3.0, 0.1, 1), ERROR, "wrong communication point");
            assert_eq!(fmi2Reset(c), OK);
            init(c);
            assert_eq!(fmi2SetRealInputDerivatives(c, &u, 1, &1, &1.0), ERROR);
            assert!(logged("sat_bad").iter().any(|(_, m)| m.contains("not supported")));
            assert_eq!(fmi2Reset(c), OK);
            init(c);
            assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), OK, "usable again after errors and resets");
            fmi2FreeInstance(c);
            assert_eq!(fmi2DoStep(c, 0.1, 0.1, 1), ERROR, "a freed instance is detected");
            assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 0.1, 1), ERROR);
            assert_eq!(fmi2DoStep(0x1000 as Fmi2Component, 0.0, 0.1, 1), ERROR);
            fmi2FreeInstance(std::ptr::null_mut());
            fmi2FreeInstance(0x1000 as Fmi2Component);
        }
    }

    #[test]
    fn instantiate_rejects_wrong_guid_type_and_location() {
        let f = sat();
        // SAFETY: the strings are NUL-terminated literals or `CString`s of `f`; the callback pointer is
        // `f.callbacks` (alive for the test) or null (refused).
        unsafe {
            let n = c"sat_guid";
            let c =
                fmi2Instantiate(n.as_ptr(), CO_SIMULATION, c"{wrong}".as_ptr(), f.uri.as_ptr(), &*f.callbacks, 0, 0);
            assert!(c.is_null());
            assert!(logged("sat_guid").iter().any(|(_, m)| m.contains("GUID mismatch")));
            let c = fmi2Instantiate(n.as_ptr(), 0, f.guid.as_ptr(), f.uri.as_ptr(), &*f.callbacks, 0, 0);
            assert!(c.is_null());
            let c =
                fmi2Instantiate(n.as_ptr(), CO_SIMULATION, f.guid.as_ptr(), c"http://x/".as_ptr(), &*f.callbacks, 0, 0);
            assert!(c.is_null());
            let c = fmi2Instantiate(n.as_ptr(), CO_SIMULATION, f.guid.as_ptr(), f.uri.as_ptr(), std::ptr::null(), 0, 0);
            assert!(c.is_null());
            assert!(logged("sat_guid").iter().any(|(_, m)| m.contains("only file: URIs")));
        }
    }

    #[test]
    fn a_panic_inside_an_entry_point_becomes_an_error_and_the_error_state() {
        let f = sat();
        // SAFETY: `c` is a live instance of this test until `fmi2FreeInstance`; the other pointers point
        // to live locals of the announced length.
        unsafe {
            let c = inst(&f, "sat_panic");
            let r = call(c, "fmi2Test", API, crate::slave::mask::RESET, |_| -> Result<Fmi2Status, String> {
                panic!("boom")
            });
            assert_eq!(r, ERROR);
            assert!(logged("sat_panic").iter().any(|(_, m)| m.contains("fmi2Test: internal panic: boom")));
            assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), ERROR, "Error state after the panic");
            assert_eq!(fmi2Reset(c), OK);
            init(c);
            fmi2FreeInstance(c);
        }
    }

    /// TwoMass driven by a torque sequence: vr 10 tau_m, 12 w_m.
    unsafe fn drive(c: Fmi2Component, k0: usize, k1: usize, out: &mut Vec<f64>) {
        for k in k0..k1 {
            let tau = (k as f64 * 0.3).sin();
            assert_eq!(fmi2SetReal(c, &10, 1, &tau), OK);
            assert_eq!(fmi2DoStep(c, k as f64 * 1e-3, 1e-3, 1), OK);
            out.push(get(c, 12));
        }
    }

    #[test]
    fn fmu_state_get_set_serialize_round_trip_and_instances_are_independent() {
        let f = fmu("TwoMass", Settings::new());
        // SAFETY: the buffers have the sizes passed; FMU-state pointers are ones the FMU handed out
        // or the never-issued `0x2000`, which the state registry refuses before any dereference.
        unsafe {
            let a = inst(&f, "tm_a");
            let b = inst(&f, "tm_b");
            init(a);
            init(b);
            let mut ya = Vec::new();
            drive(a, 0, 50, &mut ya);
            let mut s: Fmi2FmuState = std::ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(a, &mut s), OK);
            let mut n = 0usize;
            assert_eq!(fmi2SerializedFMUstateSize(a, s, &mut n), OK);
            let mut bytes = vec![0 as c_char; n];
            assert_eq!(fmi2SerializeFMUstate(a, s, bytes.as_mut_ptr(), n), OK);
            drive(a, 50, 100, &mut ya);
            // b has not moved: its own state is untouched by a's steps.
            assert_eq!(get(b, 12), 0.0);
            let mut s2: Fmi2FmuState = std::ptr::null_mut();
            assert_eq!(fmi2DeSerializeFMUstate(b, bytes.as_ptr(), n, &mut s2), OK);
            assert_eq!(fmi2SetFMUstate(b, s2), OK);
            let mut yb = Vec::new();
            drive(b, 50, 100, &mut yb);
            assert_eq!(&ya[50..], &yb[..], "deserialized continuation equals the uninterrupted run bit for bit");
            // In-memory roll-back on a itself.
            assert_eq!(fmi2SetFMUstate(a, s), OK);
            let mut yr = Vec::new();
            drive(a, 50, 100, &mut yr);
            assert_eq!(yr, yb);
            assert_eq!(fmi2FreeFMUstate(a, &mut s), OK);
            assert!(s.is_null());
            assert_eq!(fmi2SetFMUstate(a, s2), OK, "a state can be set into another instance of the same FMU");
            assert_eq!(fmi2FreeFMUstate(b, &mut s2), OK);
            let junk = b"{not a state}";
            assert_eq!(fmi2DeSerializeFMUstate(b, junk.as_ptr() as *const c_char, junk.len(), &mut s2), ERROR);
            assert!(logged("tm_b").iter().any(|(_, m)| m.contains("not a serialized torsion FMU state")));
            let dangling = 0x2000 as Fmi2FmuState;
            assert_eq!(fmi2SetFMUstate(a, dangling), ERROR);
            fmi2FreeInstance(a);
            fmi2FreeInstance(b);
        }
    }

    /// Issue 14, class 4 for FMI 2.0: edited, foreign and corrupt states are refused with
    /// their cause; states never freed by the importer are freed with their instance.
    #[test]
    fn deserialization_is_checked_and_unfreed_states_go_with_their_instance() {
        let f = fmu("TwoMass", Settings::new());
        let other = sat();
        // SAFETY: the byte buffers have the lengths passed and outlive the calls; FMU-state slots are
        // live locals; `states_owned_by` only compares addresses, so it may see the freed `c`.
        unsafe {
            let c = inst(&f, "tm_state2");
            init(c);
            let mut y = Vec::new();
            drive(c, 0, 20, &mut y);
            let bytes = |c: Fmi2Component| {
                let mut s: Fmi2FmuState = std::ptr::null_mut();
                assert_eq!(fmi2GetFMUstate(c, &mut s), OK);
                let mut n = 0usize;
                assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut n), OK);
                let mut b = vec![0 as c_char; n];
                assert_eq!(fmi2SerializeFMUstate(c, s, b.as_mut_ptr(), n), OK);
                assert_eq!(fmi2FreeFMUstate(c, &mut s), OK);
                b.iter().map(|&x| x as u8).collect::<Vec<u8>>()
            };
            let good = bytes(c);
            let mut v: serde_json::Value = serde_json::from_slice(&good).unwrap();
            v["values"][0] = (-1.0f64).to_bits().into(); // vr 0: Jm
            let edited = crate::fmustate::reseal(&mut v);
            let s = inst(&other, "sat_state2");
            init(s);
            let foreign = bytes(s);
            for (b, want) in [
                (&edited, "Jm = -1, which is out of range"),
                (&foreign, "saved by an FMU of kind Saturation"),
                (&good[..good.len() - 3].to_vec(), "not a serialized torsion FMU state"),
            ] {
                let mut st: Fmi2FmuState = std::ptr::null_mut();
                assert_eq!(fmi2DeSerializeFMUstate(c, b.as_ptr() as *const c_char, b.len(), &mut st), ERROR);
                let last = logged("tm_state2").pop().unwrap().1;
                assert!(last.contains("fmi2DeSerializeFMUstate") && last.contains(want), "{want}: {last}");
                assert_eq!(fmi2Reset(c), OK);
            }
            fmi2FreeInstance(s);
            init(c);
            for _ in 0..20_000 {
                let mut st: Fmi2FmuState = std::ptr::null_mut();
                assert_eq!(fmi2GetFMUstate(c, &mut st), OK);
            }
            assert_eq!(crate::abi::states_owned_by(c), 20_000);
            fmi2FreeInstance(c);
            assert_eq!(crate::abi::states_owned_by(c), 0);
        }
    }
}
