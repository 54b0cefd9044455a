//! The C side of FMI 2.0 and FMI 3.0: the platform types, the callback and struct types, and
//! one Rust function-pointer type per `typedef` of `fmi2FunctionTypes.h` and
//! `fmi3FunctionTypes.h` (`fmi2DoStepTYPE`, …), spelled with the header's own type names.
//!
//! Export (`torsion-fmi`) checks each of its `extern "C"` entry points against these types at
//! compile time; import (`torsion-fmu`) resolves its function pointers with them. Every
//! definition here is checked against the official headers (the copies FMPy ships in
//! `fmpy/c-code`) by `tests/c_headers.rs`: it writes a C file that, for every function type,
//! asserts with `__builtin_types_compatible_p` that the header's type and the type spelled from
//! [`FMI2_FUNCTION_TYPES`] / [`FMI3_FUNCTION_TYPES`] are the same, and checks the size, alignment
//! and signedness of every platform type and the field offsets of every struct; a mismatch does
//! not compile.
#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use std::ffi::{c_char, c_int, c_uint, c_void};

/// A function type as written here: its name, the Rust text of its return type (`None` =
/// `void`) and of its parameter types, and whether it is variadic.
#[derive(Debug, Clone, Copy)]
pub struct Signature {
    /// The typedef's name (`fmi2DoStepTYPE`, `fmi2CallbackLogger`).
    pub name: &'static str,
    /// Return type (`None` = `void`).
    pub ret: Option<&'static str>,
    /// Parameter types.
    pub params: &'static [&'static str],
    /// `...` after the parameters.
    pub variadic: bool,
}

/// A platform type: its name, the Rust text of its definition, size, alignment and (integers) signedness.
#[derive(Debug, Clone, Copy)]
pub struct PlatformType {
    /// The typedef's name.
    pub name: &'static str,
    /// The Rust type it is defined as.
    pub rust: &'static str,
    /// `size_of` of the Rust type.
    pub size: usize,
    /// `align_of` of the Rust type.
    pub align: usize,
    /// `Some(true)` signed integer, `Some(false)` unsigned integer or bool, `None` float or pointer.
    pub signed: Option<bool>,
    /// Checked by size, alignment and values, not by type identity: the C enums (GCC makes an
    /// enum without negative enumerators `unsigned int`, torsion passes `int`) and C `bool`
    /// (read as a byte, see [`fmi3Boolean`]).
    pub by_layout: bool,
}

/// A `#[repr(C)]` struct of the headers: its name, size and the offsets of its fields.
#[derive(Debug, Clone, Copy)]
pub struct StructLayout {
    /// The typedef's name.
    pub name: &'static str,
    /// `size_of`.
    pub size: usize,
    /// (field, offset).
    pub fields: &'static [(&'static str, usize)],
}

trait Signedness {
    const SIGNED: Option<bool>;
}
macro_rules! signedness {
    ($($t:ty => $s:expr),* $(,)?) => { $(impl Signedness for $t { const SIGNED: Option<bool> = $s; })* };
}
signedness!(i8 => Some(true), i16 => Some(true), i32 => Some(true), i64 => Some(true),
            u8 => Some(false), u16 => Some(false), u32 => Some(false), u64 => Some(false), usize => Some(false),
            bool => Some(false), f32 => None, f64 => None, *mut c_void => None, *const c_char => None, *const u8 => None);

macro_rules! platform_types {
    ($table:ident; $($(#[$m:meta])* $name:ident = $t:ty $(, $layout:ident)?;)*) => {
        $($(#[$m])* pub type $name = $t;)*
        /// Every platform type of this header, for the header check.
        pub const $table: &[PlatformType] = &[$(PlatformType {
            name: stringify!($name),
            rust: stringify!($t),
            size: std::mem::size_of::<$t>(),
            align: std::mem::align_of::<$t>(),
            signed: <$t as Signedness>::SIGNED,
            by_layout: false $(|| stringify!($layout).len() > 0)?,
        }),*];
    };
}

macro_rules! ret_text {
    () => {
        None
    };
    ($t:ty) => {
        Some(stringify!($t))
    };
}

macro_rules! function_types {
    ($table:ident; $($(#[$m:meta])* $name:ident = fn($($p:ty),*) $(-> $r:ty)?;)*) => {
        $($(#[$m])* pub type $name = unsafe extern "C" fn($($p),*) $(-> $r)?;)*
        /// Every function type of this header, for the header check.
        pub const $table: &[Signature] = &[$(Signature {
            name: stringify!($name),
            ret: ret_text!($($r)?),
            params: &[$(stringify!($p)),*],
            variadic: false,
        }),*];
    };
}

// ───────────────────────────── FMI 2.0 ─────────────────────────────

platform_types! { FMI2_PLATFORM_TYPES;
    /// `fmi2Component`: the instance handle.
    fmi2Component = *mut c_void;
    /// `fmi2ComponentEnvironment`: the importer's pointer handed back to the callbacks.
    fmi2ComponentEnvironment = *mut c_void;
    /// `fmi2FMUstate`.
    fmi2FMUstate = *mut c_void;
    /// `fmi2ValueReference` (`unsigned int`).
    fmi2ValueReference = c_uint;
    /// `fmi2Real` (`double`).
    fmi2Real = f64;
    /// `fmi2Integer` (`int`).
    fmi2Integer = c_int;
    /// `fmi2Boolean` (`int`: `fmi2True` = 1, `fmi2False` = 0).
    fmi2Boolean = c_int;
    /// `fmi2Char` (`char`).
    fmi2Char = c_char;
    /// `fmi2String` (`const fmi2Char*`).
    fmi2String = *const c_char;
    /// `fmi2Byte` (`char`).
    fmi2Byte = c_char;
    /// `fmi2Status` (a C enum: `fmi2OK` = 0 … `fmi2Pending` = 5; see [`crate::Status`]).
    fmi2Status = c_int, by_layout;
    /// `fmi2Type` (`fmi2ModelExchange` = 0, `fmi2CoSimulation` = 1).
    fmi2Type = c_int, by_layout;
    /// `fmi2StatusKind` (`fmi2DoStepStatus` = 0 … `fmi2Terminated` = 3).
    fmi2StatusKind = c_int, by_layout;
}

/// `fmi2True`.
pub const fmi2True: fmi2Boolean = 1;
/// `fmi2False`.
pub const fmi2False: fmi2Boolean = 0;
/// `fmi2CoSimulation`.
pub const fmi2CoSimulation: fmi2Type = 1;
/// `fmi2ModelExchange`.
pub const fmi2ModelExchange: fmi2Type = 0;
/// `fmi2DoStepStatus`.
pub const fmi2DoStepStatus: fmi2StatusKind = 0;
/// `fmi2PendingStatus`.
pub const fmi2PendingStatus: fmi2StatusKind = 1;
/// `fmi2LastSuccessfulTime`.
pub const fmi2LastSuccessfulTime: fmi2StatusKind = 2;
/// `fmi2Terminated`.
pub const fmi2Terminated: fmi2StatusKind = 3;

/// The enumerators and constants above and of FMI 3 (name, value), for the header check.
pub const ENUMERATORS: &[(&str, i64)] = &[
    ("fmi2True", fmi2True as i64),
    ("fmi2False", fmi2False as i64),
    ("fmi2ModelExchange", fmi2ModelExchange as i64),
    ("fmi2CoSimulation", fmi2CoSimulation as i64),
    ("fmi2DoStepStatus", fmi2DoStepStatus as i64),
    ("fmi2PendingStatus", fmi2PendingStatus as i64),
    ("fmi2LastSuccessfulTime", fmi2LastSuccessfulTime as i64),
    ("fmi2Terminated", fmi2Terminated as i64),
    ("fmi2OK", 0),
    ("fmi2Warning", 1),
    ("fmi2Discard", 2),
    ("fmi2Error", 3),
    ("fmi2Fatal", 4),
    ("fmi2Pending", 5),
    ("fmi3OK", 0),
    ("fmi3Warning", 1),
    ("fmi3Discard", 2),
    ("fmi3Error", 3),
    ("fmi3Fatal", 4),
    ("fmi3Independent", 0),
    ("fmi3Constant", 1),
    ("fmi3Fixed", 2),
    ("fmi3Tunable", 3),
    ("fmi3Discrete", 4),
    ("fmi3Dependent", 5),
    ("fmi3IntervalNotYetKnown", 0),
    ("fmi3IntervalUnchanged", 1),
    ("fmi3IntervalChanged", 2),
];

/// `fmi2CallbackLogger`: `void (fmi2ComponentEnvironment, fmi2String instanceName, fmi2Status, fmi2String category, fmi2String message, ...)`.
pub type fmi2CallbackLogger =
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);

function_types! { FMI2_CALLBACK_TYPES;
    /// `fmi2CallbackAllocateMemory`.
    fmi2CallbackAllocateMemory = fn(usize, usize) -> *mut c_void;
    /// `fmi2CallbackFreeMemory`.
    fmi2CallbackFreeMemory = fn(*mut c_void);
    /// `fmi2StepFinished`.
    fmi2StepFinished = fn(fmi2ComponentEnvironment, fmi2Status);
}

/// The variadic logger's signature (not expressible by the table macro).
pub const FMI2_LOGGER: Signature = Signature {
    name: "fmi2CallbackLogger",
    ret: None,
    params: &["fmi2ComponentEnvironment", "fmi2String", "fmi2Status", "fmi2String", "fmi2String"],
    variadic: true,
};

/// `fmi2CallbackFunctions` (the importer keeps it at a fixed address for the instance's life).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct fmi2CallbackFunctions {
    /// `logger` (required).
    pub logger: Option<fmi2CallbackLogger>,
    /// `allocateMemory` (required unless `canNotUseMemoryManagementFunctions`).
    pub allocateMemory: Option<fmi2CallbackAllocateMemory>,
    /// `freeMemory`.
    pub freeMemory: Option<fmi2CallbackFreeMemory>,
    /// `stepFinished` (asynchronous `fmi2DoStep` only).
    pub stepFinished: Option<fmi2StepFinished>,
    /// `componentEnvironment`.
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// `fmi2EventInfo` (Model Exchange `fmi2NewDiscreteStates`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct fmi2EventInfo {
    /// `newDiscreteStatesNeeded`.
    pub newDiscreteStatesNeeded: fmi2Boolean,
    /// `terminateSimulation`.
    pub terminateSimulation: fmi2Boolean,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    /// `valuesOfContinuousStatesChanged`.
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    /// `nextEventTimeDefined`.
    pub nextEventTimeDefined: fmi2Boolean,
    /// `nextEventTime`.
    pub nextEventTime: fmi2Real,
}

macro_rules! layout {
    ($t:ident { $($f:ident),* }) => {
        StructLayout { name: stringify!($t), size: std::mem::size_of::<$t>(), fields: &[$((stringify!($f), std::mem::offset_of!($t, $f))),*] }
    };
}

/// The structs of `fmi2FunctionTypes.h`, for the header check.
pub const FMI2_STRUCTS: &[StructLayout] = &[
    layout!(fmi2CallbackFunctions { logger, allocateMemory, freeMemory, stepFinished, componentEnvironment }),
    layout!(fmi2EventInfo {
        newDiscreteStatesNeeded,
        terminateSimulation,
        nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged,
        nextEventTimeDefined,
        nextEventTime
    }),
];

function_types! { FMI2_FUNCTION_TYPES;
    /// `fmi2GetTypesPlatform`.
    fmi2GetTypesPlatformTYPE = fn() -> *const c_char;
    /// `fmi2GetVersion`.
    fmi2GetVersionTYPE = fn() -> *const c_char;
    /// `fmi2SetDebugLogging`.
    fmi2SetDebugLoggingTYPE = fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
    /// `fmi2Instantiate`.
    fmi2InstantiateTYPE = fn(fmi2String, fmi2Type, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> fmi2Component;
    /// `fmi2FreeInstance`.
    fmi2FreeInstanceTYPE = fn(fmi2Component);
    /// `fmi2SetupExperiment`.
    fmi2SetupExperimentTYPE = fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
    /// `fmi2EnterInitializationMode`.
    fmi2EnterInitializationModeTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2ExitInitializationMode`.
    fmi2ExitInitializationModeTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2Terminate`.
    fmi2TerminateTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2Reset`.
    fmi2ResetTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2GetReal`.
    fmi2GetRealTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
    /// `fmi2GetInteger`.
    fmi2GetIntegerTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status;
    /// `fmi2GetBoolean`.
    fmi2GetBooleanTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Boolean) -> fmi2Status;
    /// `fmi2GetString`.
    fmi2GetStringTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2String) -> fmi2Status;
    /// `fmi2SetReal`.
    fmi2SetRealTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
    /// `fmi2SetInteger`.
    fmi2SetIntegerTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
    /// `fmi2SetBoolean`.
    fmi2SetBooleanTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status;
    /// `fmi2SetString`.
    fmi2SetStringTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2String) -> fmi2Status;
    /// `fmi2GetFMUstate`.
    fmi2GetFMUstateTYPE = fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    /// `fmi2SetFMUstate`.
    fmi2SetFMUstateTYPE = fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
    /// `fmi2FreeFMUstate`.
    fmi2FreeFMUstateTYPE = fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    /// `fmi2SerializedFMUstateSize`.
    fmi2SerializedFMUstateSizeTYPE = fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
    /// `fmi2SerializeFMUstate`.
    fmi2SerializeFMUstateTYPE = fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
    /// `fmi2DeSerializeFMUstate`.
    fmi2DeSerializeFMUstateTYPE = fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
    /// `fmi2GetDirectionalDerivative`.
    fmi2GetDirectionalDerivativeTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2ValueReference, usize, *const fmi2Real, *mut fmi2Real) -> fmi2Status;
    /// `fmi2EnterEventMode`.
    fmi2EnterEventModeTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2NewDiscreteStates`.
    fmi2NewDiscreteStatesTYPE = fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status;
    /// `fmi2EnterContinuousTimeMode`.
    fmi2EnterContinuousTimeModeTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2CompletedIntegratorStep`.
    fmi2CompletedIntegratorStepTYPE = fn(fmi2Component, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> fmi2Status;
    /// `fmi2SetTime`.
    fmi2SetTimeTYPE = fn(fmi2Component, fmi2Real) -> fmi2Status;
    /// `fmi2SetContinuousStates`.
    fmi2SetContinuousStatesTYPE = fn(fmi2Component, *const fmi2Real, usize) -> fmi2Status;
    /// `fmi2GetDerivatives`.
    fmi2GetDerivativesTYPE = fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
    /// `fmi2GetEventIndicators`.
    fmi2GetEventIndicatorsTYPE = fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
    /// `fmi2GetContinuousStates`.
    fmi2GetContinuousStatesTYPE = fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
    /// `fmi2GetNominalsOfContinuousStates`.
    fmi2GetNominalsOfContinuousStatesTYPE = fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
    /// `fmi2SetRealInputDerivatives`.
    fmi2SetRealInputDerivativesTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *const fmi2Real) -> fmi2Status;
    /// `fmi2GetRealOutputDerivatives`.
    fmi2GetRealOutputDerivativesTYPE = fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *mut fmi2Real) -> fmi2Status;
    /// `fmi2DoStep`.
    fmi2DoStepTYPE = fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
    /// `fmi2CancelStep`.
    fmi2CancelStepTYPE = fn(fmi2Component) -> fmi2Status;
    /// `fmi2GetStatus`.
    fmi2GetStatusTYPE = fn(fmi2Component, fmi2StatusKind, *mut fmi2Status) -> fmi2Status;
    /// `fmi2GetRealStatus`.
    fmi2GetRealStatusTYPE = fn(fmi2Component, fmi2StatusKind, *mut fmi2Real) -> fmi2Status;
    /// `fmi2GetIntegerStatus`.
    fmi2GetIntegerStatusTYPE = fn(fmi2Component, fmi2StatusKind, *mut fmi2Integer) -> fmi2Status;
    /// `fmi2GetBooleanStatus`.
    fmi2GetBooleanStatusTYPE = fn(fmi2Component, fmi2StatusKind, *mut fmi2Boolean) -> fmi2Status;
    /// `fmi2GetStringStatus`.
    fmi2GetStringStatusTYPE = fn(fmi2Component, fmi2StatusKind, *mut fmi2String) -> fmi2Status;
}

// ───────────────────────────── FMI 3.0 ─────────────────────────────

platform_types! { FMI3_PLATFORM_TYPES;
    /// `fmi3Instance`: the instance handle.
    fmi3Instance = *mut c_void;
    /// `fmi3InstanceEnvironment`: the importer's pointer handed back to the callbacks.
    fmi3InstanceEnvironment = *mut c_void;
    /// `fmi3FMUState`.
    fmi3FMUState = *mut c_void;
    /// `fmi3ValueReference` (`uint32_t`).
    fmi3ValueReference = u32;
    /// `fmi3Float32` (`float`).
    fmi3Float32 = f32;
    /// `fmi3Float64` (`double`).
    fmi3Float64 = f64;
    /// `fmi3Int8`.
    fmi3Int8 = i8;
    /// `fmi3UInt8`.
    fmi3UInt8 = u8;
    /// `fmi3Int16`.
    fmi3Int16 = i16;
    /// `fmi3UInt16`.
    fmi3UInt16 = u16;
    /// `fmi3Int32`.
    fmi3Int32 = i32;
    /// `fmi3UInt32`.
    fmi3UInt32 = u32;
    /// `fmi3Int64`.
    fmi3Int64 = i64;
    /// `fmi3UInt64`.
    fmi3UInt64 = u64;
    /// `fmi3Boolean` (C `bool`), read as its byte: a value other than 0 or 1 from the other side
    /// of the ABI is then a value to check, not undefined behaviour (a Rust `bool` must be 0 or 1).
    fmi3Boolean = u8, by_layout;
    /// `fmi3Char` (`char`).
    fmi3Char = c_char;
    /// `fmi3String` (`const fmi3Char*`).
    fmi3String = *const c_char;
    /// `fmi3Byte` (`uint8_t`).
    fmi3Byte = u8;
    /// `fmi3Binary` (`const fmi3Byte*`).
    fmi3Binary = *const u8;
    /// `fmi3Clock` (C `bool`: active or not), read as its byte like [`fmi3Boolean`].
    fmi3Clock = u8, by_layout;
    /// `fmi3Status` (a C enum: `fmi3OK` = 0 … `fmi3Fatal` = 4; see [`crate::Status`]).
    fmi3Status = c_int, by_layout;
    /// `fmi3DependencyKind` (`fmi3Independent` = 0 … `fmi3Dependent` = 5).
    fmi3DependencyKind = c_int, by_layout;
    /// `fmi3IntervalQualifier` (`fmi3IntervalNotYetKnown` = 0, `fmi3IntervalUnchanged`, `fmi3IntervalChanged`).
    fmi3IntervalQualifier = c_int, by_layout;
}

function_types! { FMI3_CALLBACK_TYPES;
    /// `fmi3LogMessageCallback`.
    fmi3LogMessageCallback = fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
    /// `fmi3ClockUpdateCallback`.
    fmi3ClockUpdateCallback = fn(fmi3InstanceEnvironment);
    /// `fmi3IntermediateUpdateCallback`.
    fmi3IntermediateUpdateCallback = fn(fmi3InstanceEnvironment, fmi3Float64, fmi3Boolean, fmi3Boolean, fmi3Boolean, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Float64);
    /// `fmi3LockPreemptionCallback`.
    fmi3LockPreemptionCallback = fn();
    /// `fmi3UnlockPreemptionCallback`.
    fmi3UnlockPreemptionCallback = fn();
}

function_types! { FMI3_FUNCTION_TYPES;
    /// `fmi3GetVersion`.
    fmi3GetVersionTYPE = fn() -> *const c_char;
    /// `fmi3SetDebugLogging`.
    fmi3SetDebugLoggingTYPE = fn(fmi3Instance, fmi3Boolean, usize, *const fmi3String) -> fmi3Status;
    /// `fmi3InstantiateModelExchange`.
    fmi3InstantiateModelExchangeTYPE = fn(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>) -> fmi3Instance;
    /// `fmi3InstantiateCoSimulation`.
    fmi3InstantiateCoSimulationTYPE = fn(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3Boolean, fmi3Boolean, *const fmi3ValueReference, usize, fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>, Option<fmi3IntermediateUpdateCallback>) -> fmi3Instance;
    /// `fmi3InstantiateScheduledExecution`.
    fmi3InstantiateScheduledExecutionTYPE = fn(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>, Option<fmi3ClockUpdateCallback>, Option<fmi3LockPreemptionCallback>, Option<fmi3UnlockPreemptionCallback>) -> fmi3Instance;
    /// `fmi3FreeInstance`.
    fmi3FreeInstanceTYPE = fn(fmi3Instance);
    /// `fmi3EnterInitializationMode`.
    fmi3EnterInitializationModeTYPE = fn(fmi3Instance, fmi3Boolean, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Float64) -> fmi3Status;
    /// `fmi3ExitInitializationMode`.
    fmi3ExitInitializationModeTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3EnterEventMode`.
    fmi3EnterEventModeTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3Terminate`.
    fmi3TerminateTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3Reset`.
    fmi3ResetTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3GetFloat32`.
    fmi3GetFloat32TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Float32, usize) -> fmi3Status;
    /// `fmi3GetFloat64`.
    fmi3GetFloat64TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetInt8`.
    fmi3GetInt8TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Int8, usize) -> fmi3Status;
    /// `fmi3GetUInt8`.
    fmi3GetUInt8TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt8, usize) -> fmi3Status;
    /// `fmi3GetInt16`.
    fmi3GetInt16TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Int16, usize) -> fmi3Status;
    /// `fmi3GetUInt16`.
    fmi3GetUInt16TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt16, usize) -> fmi3Status;
    /// `fmi3GetInt32`.
    fmi3GetInt32TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Int32, usize) -> fmi3Status;
    /// `fmi3GetUInt32`.
    fmi3GetUInt32TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt32, usize) -> fmi3Status;
    /// `fmi3GetInt64`.
    fmi3GetInt64TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Int64, usize) -> fmi3Status;
    /// `fmi3GetUInt64`.
    fmi3GetUInt64TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt64, usize) -> fmi3Status;
    /// `fmi3GetBoolean`.
    fmi3GetBooleanTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Boolean, usize) -> fmi3Status;
    /// `fmi3GetString`.
    fmi3GetStringTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3String, usize) -> fmi3Status;
    /// `fmi3GetBinary`.
    fmi3GetBinaryTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut usize, *mut fmi3Binary, usize) -> fmi3Status;
    /// `fmi3GetClock`.
    fmi3GetClockTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Clock) -> fmi3Status;
    /// `fmi3SetFloat32`.
    fmi3SetFloat32TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Float32, usize) -> fmi3Status;
    /// `fmi3SetFloat64`.
    fmi3SetFloat64TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Float64, usize) -> fmi3Status;
    /// `fmi3SetInt8`.
    fmi3SetInt8TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Int8, usize) -> fmi3Status;
    /// `fmi3SetUInt8`.
    fmi3SetUInt8TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt8, usize) -> fmi3Status;
    /// `fmi3SetInt16`.
    fmi3SetInt16TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Int16, usize) -> fmi3Status;
    /// `fmi3SetUInt16`.
    fmi3SetUInt16TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt16, usize) -> fmi3Status;
    /// `fmi3SetInt32`.
    fmi3SetInt32TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Int32, usize) -> fmi3Status;
    /// `fmi3SetUInt32`.
    fmi3SetUInt32TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt32, usize) -> fmi3Status;
    /// `fmi3SetInt64`.
    fmi3SetInt64TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Int64, usize) -> fmi3Status;
    /// `fmi3SetUInt64`.
    fmi3SetUInt64TYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt64, usize) -> fmi3Status;
    /// `fmi3SetBoolean`.
    fmi3SetBooleanTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Boolean, usize) -> fmi3Status;
    /// `fmi3SetString`.
    fmi3SetStringTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3String, usize) -> fmi3Status;
    /// `fmi3SetBinary`.
    fmi3SetBinaryTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const usize, *const fmi3Binary, usize) -> fmi3Status;
    /// `fmi3SetClock`.
    fmi3SetClockTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Clock) -> fmi3Status;
    /// `fmi3GetNumberOfVariableDependencies`.
    fmi3GetNumberOfVariableDependenciesTYPE = fn(fmi3Instance, fmi3ValueReference, *mut usize) -> fmi3Status;
    /// `fmi3GetVariableDependencies`.
    fmi3GetVariableDependenciesTYPE = fn(fmi3Instance, fmi3ValueReference, *mut usize, *mut fmi3ValueReference, *mut usize, *mut fmi3DependencyKind, usize) -> fmi3Status;
    /// `fmi3GetFMUState`.
    fmi3GetFMUStateTYPE = fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    /// `fmi3SetFMUState`.
    fmi3SetFMUStateTYPE = fn(fmi3Instance, fmi3FMUState) -> fmi3Status;
    /// `fmi3FreeFMUState`.
    fmi3FreeFMUStateTYPE = fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    /// `fmi3SerializedFMUStateSize`.
    fmi3SerializedFMUStateSizeTYPE = fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status;
    /// `fmi3SerializeFMUState`.
    fmi3SerializeFMUStateTYPE = fn(fmi3Instance, fmi3FMUState, *mut fmi3Byte, usize) -> fmi3Status;
    /// `fmi3DeserializeFMUState`.
    fmi3DeserializeFMUStateTYPE = fn(fmi3Instance, *const fmi3Byte, usize, *mut fmi3FMUState) -> fmi3Status;
    /// `fmi3GetDirectionalDerivative`.
    fmi3GetDirectionalDerivativeTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3ValueReference, usize, *const fmi3Float64, usize, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetAdjointDerivative`.
    fmi3GetAdjointDerivativeTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3ValueReference, usize, *const fmi3Float64, usize, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3EnterConfigurationMode`.
    fmi3EnterConfigurationModeTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3ExitConfigurationMode`.
    fmi3ExitConfigurationModeTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3GetIntervalDecimal`.
    fmi3GetIntervalDecimalTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Float64, *mut fmi3IntervalQualifier) -> fmi3Status;
    /// `fmi3GetIntervalFraction`.
    fmi3GetIntervalFractionTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt64, *mut fmi3UInt64, *mut fmi3IntervalQualifier) -> fmi3Status;
    /// `fmi3GetShiftDecimal`.
    fmi3GetShiftDecimalTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Float64) -> fmi3Status;
    /// `fmi3GetShiftFraction`.
    fmi3GetShiftFractionTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt64, *mut fmi3UInt64) -> fmi3Status;
    /// `fmi3SetIntervalDecimal`.
    fmi3SetIntervalDecimalTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Float64) -> fmi3Status;
    /// `fmi3SetIntervalFraction`.
    fmi3SetIntervalFractionTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt64, *const fmi3UInt64) -> fmi3Status;
    /// `fmi3SetShiftDecimal`.
    fmi3SetShiftDecimalTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Float64) -> fmi3Status;
    /// `fmi3SetShiftFraction`.
    fmi3SetShiftFractionTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt64, *const fmi3UInt64) -> fmi3Status;
    /// `fmi3EvaluateDiscreteStates`.
    fmi3EvaluateDiscreteStatesTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3UpdateDiscreteStates`.
    fmi3UpdateDiscreteStatesTYPE = fn(fmi3Instance, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Float64) -> fmi3Status;
    /// `fmi3EnterContinuousTimeMode`.
    fmi3EnterContinuousTimeModeTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3CompletedIntegratorStep`.
    fmi3CompletedIntegratorStepTYPE = fn(fmi3Instance, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean) -> fmi3Status;
    /// `fmi3SetTime`.
    fmi3SetTimeTYPE = fn(fmi3Instance, fmi3Float64) -> fmi3Status;
    /// `fmi3SetContinuousStates`.
    fmi3SetContinuousStatesTYPE = fn(fmi3Instance, *const fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetContinuousStateDerivatives`.
    fmi3GetContinuousStateDerivativesTYPE = fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetEventIndicators`.
    fmi3GetEventIndicatorsTYPE = fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetContinuousStates`.
    fmi3GetContinuousStatesTYPE = fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetNominalsOfContinuousStates`.
    fmi3GetNominalsOfContinuousStatesTYPE = fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3GetNumberOfEventIndicators`.
    fmi3GetNumberOfEventIndicatorsTYPE = fn(fmi3Instance, *mut usize) -> fmi3Status;
    /// `fmi3GetNumberOfContinuousStates`.
    fmi3GetNumberOfContinuousStatesTYPE = fn(fmi3Instance, *mut usize) -> fmi3Status;
    /// `fmi3EnterStepMode`.
    fmi3EnterStepModeTYPE = fn(fmi3Instance) -> fmi3Status;
    /// `fmi3GetOutputDerivatives`.
    fmi3GetOutputDerivativesTYPE = fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Int32, *mut fmi3Float64, usize) -> fmi3Status;
    /// `fmi3DoStep`.
    fmi3DoStepTYPE = fn(fmi3Instance, fmi3Float64, fmi3Float64, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Float64) -> fmi3Status;
    /// `fmi3ActivateModelPartition`.
    fmi3ActivateModelPartitionTYPE = fn(fmi3Instance, fmi3ValueReference, fmi3Float64) -> fmi3Status;
}
