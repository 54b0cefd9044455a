//! The Model Exchange half of the FMI C ABI: the function table [`MeFns`] (resolved by
//! [`crate::abi::Library::load_model_exchange`]) and the Model Exchange calls of
//! [`RawInstance`]. The rules of [`crate::abi`] hold here too: every function resolved
//! before the first call, every slice checked for length, `Fatal` ends all calls.
#![allow(unsafe_code)] // an FMI C ABI module: each unsafe block carries a `// SAFETY:` comment

use crate::abi::{check, Failure, LoadError, RawInstance};
use crate::model::FmiVersion;
use torsion_fmi_schema::c;

#[derive(Clone, Copy)]
pub(crate) struct Me2 {
    enter_event_mode: c::fmi2EnterEventModeTYPE,
    new_discrete_states: c::fmi2NewDiscreteStatesTYPE,
    enter_continuous_time_mode: c::fmi2EnterContinuousTimeModeTYPE,
    completed_integrator_step: c::fmi2CompletedIntegratorStepTYPE,
    set_time: c::fmi2SetTimeTYPE,
    set_continuous_states: c::fmi2SetContinuousStatesTYPE,
    get_derivatives: c::fmi2GetDerivativesTYPE,
    get_event_indicators: c::fmi2GetEventIndicatorsTYPE,
    get_continuous_states: c::fmi2GetContinuousStatesTYPE,
    get_nominals: c::fmi2GetNominalsOfContinuousStatesTYPE,
}

#[derive(Clone, Copy)]
pub(crate) struct Me3 {
    instantiate: c::fmi3InstantiateModelExchangeTYPE,
    enter_event_mode: c::fmi3EnterEventModeTYPE,
    update_discrete_states: c::fmi3UpdateDiscreteStatesTYPE,
    enter_continuous_time_mode: c::fmi3EnterContinuousTimeModeTYPE,
    completed_integrator_step: c::fmi3CompletedIntegratorStepTYPE,
    set_time: c::fmi3SetTimeTYPE,
    set_continuous_states: c::fmi3SetContinuousStatesTYPE,
    get_derivatives: c::fmi3GetContinuousStateDerivativesTYPE,
    get_event_indicators: c::fmi3GetEventIndicatorsTYPE,
    get_continuous_states: c::fmi3GetContinuousStatesTYPE,
    get_nominals: c::fmi3GetNominalsOfContinuousStatesTYPE,
}

/// The Model Exchange functions of a binary.
#[derive(Clone, Copy)]
pub(crate) enum MeFns {
    V2(Me2),
    V3(Me3),
}

/// What the event iteration's `fmi2NewDiscreteStates` / `fmi3UpdateDiscreteStates` returned.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DiscreteUpdate {
    /// `newDiscreteStatesNeeded`: iterate again.
    pub again: bool,
    /// `terminateSimulation`.
    pub terminate: bool,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominals_changed: bool,
    /// `valuesOfContinuousStatesChanged`.
    pub values_changed: bool,
    /// `nextEventTime` when `nextEventTimeDefined`.
    pub next_time: Option<f64>,
}

const ME: &str = " (Model Exchange)";

impl MeFns {
    /// Resolve every Model Exchange function of `version` in `lib`.
    pub(crate) fn resolve(lib: &libloading::Library, version: FmiVersion) -> Result<MeFns, LoadError> {
        macro_rules! sym {
            ($name:literal) => {{
                // SAFETY: the symbol is declared by the FMI standard with exactly this
                // signature (the field's type); the pointer is used only while `lib` lives
                // (`crate::abi::Library` keeps both).
                match unsafe { lib.get(concat!($name, "\0").as_bytes()) } {
                    Ok(f) => *f,
                    Err(_) => return Err(LoadError::Missing { symbol: $name.to_string(), why: ME }),
                }
            }};
        }
        Ok(match version {
            FmiVersion::Fmi2 => MeFns::V2(Me2 {
                enter_event_mode: sym!("fmi2EnterEventMode"),
                new_discrete_states: sym!("fmi2NewDiscreteStates"),
                enter_continuous_time_mode: sym!("fmi2EnterContinuousTimeMode"),
                completed_integrator_step: sym!("fmi2CompletedIntegratorStep"),
                set_time: sym!("fmi2SetTime"),
                set_continuous_states: sym!("fmi2SetContinuousStates"),
                get_derivatives: sym!("fmi2GetDerivatives"),
                get_event_indicators: sym!("fmi2GetEventIndicators"),
                get_continuous_states: sym!("fmi2GetContinuousStates"),
                get_nominals: sym!("fmi2GetNominalsOfContinuousStates"),
            }),
            FmiVersion::Fmi3 => MeFns::V3(Me3 {
                instantiate: sym!("fmi3InstantiateModelExchange"),
                enter_event_mode: sym!("fmi3EnterEventMode"),
                update_discrete_states: sym!("fmi3UpdateDiscreteStates"),
                enter_continuous_time_mode: sym!("fmi3EnterContinuousTimeMode"),
                completed_integrator_step: sym!("fmi3CompletedIntegratorStep"),
                set_time: sym!("fmi3SetTime"),
                set_continuous_states: sym!("fmi3SetContinuousStates"),
                get_derivatives: sym!("fmi3GetContinuousStateDerivatives"),
                get_event_indicators: sym!("fmi3GetEventIndicators"),
                get_continuous_states: sym!("fmi3GetContinuousStates"),
                get_nominals: sym!("fmi3GetNominalsOfContinuousStates"),
            }),
        })
    }

    /// `fmi3InstantiateModelExchange` (FMI 3 only).
    pub(crate) fn instantiate3(&self) -> Option<c::fmi3InstantiateModelExchangeTYPE> {
        match self {
            MeFns::V3(f) => Some(f.instantiate),
            MeFns::V2(_) => None,
        }
    }
}

/// The C function for a vector call (`double*` and its length) of both versions.
type VecFn<P> = unsafe extern "C" fn(*mut std::ffi::c_void, P, usize) -> std::ffi::c_int;

impl RawInstance {
    /// The Model Exchange functions, after noting the call of `v2` (FMI 2) or `v3` (FMI 3)
    /// to the call observer (an FMU host names the function a crash was in).
    fn me(&self, v2: &'static str, v3: &'static str) -> Result<MeFns, Failure> {
        let function = if matches!(self.lib.me, Some(MeFns::V3(_))) { v3 } else { v2 };
        self.dead(function)?;
        self.lib.me.ok_or(Failure {
            function,
            outcome: "not called: the instance is not a Model Exchange instance".into(),
            fatal: false,
        })
    }

    fn finish(&mut self, function: &'static str, s: std::ffi::c_int) -> Result<(), Failure> {
        let r = check(function, s);
        self.guard(function, r)
    }

    /// `EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> Result<(), Failure> {
        let (name, s) = match self.me("fmi2EnterEventMode", "fmi3EnterEventMode")? {
            // SAFETY: live instance handle.
            MeFns::V2(f) => ("fmi2EnterEventMode", unsafe { (f.enter_event_mode)(self.c()) }),
            // SAFETY: live instance handle.
            MeFns::V3(f) => ("fmi3EnterEventMode", unsafe { (f.enter_event_mode)(self.c()) }),
        };
        self.finish(name, s)
    }

    /// `EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Result<(), Failure> {
        let (name, s) = match self.me("fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode")? {
            // SAFETY: live instance handle.
            MeFns::V2(f) => ("fmi2EnterContinuousTimeMode", unsafe { (f.enter_continuous_time_mode)(self.c()) }),
            // SAFETY: live instance handle.
            MeFns::V3(f) => ("fmi3EnterContinuousTimeMode", unsafe { (f.enter_continuous_time_mode)(self.c()) }),
        };
        self.finish(name, s)
    }

    /// One step of the event iteration: `fmi2NewDiscreteStates` / `fmi3UpdateDiscreteStates`.
    pub fn new_discrete_states(&mut self) -> Result<DiscreteUpdate, Failure> {
        match self.me("fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates")? {
            MeFns::V2(f) => {
                let mut e = c::fmi2EventInfo::default();
                // SAFETY: live instance handle; `e` is a valid `fmi2EventInfo` out-pointer.
                let s = unsafe { (f.new_discrete_states)(self.c(), &mut e) };
                self.finish("fmi2NewDiscreteStates", s)?;
                Ok(DiscreteUpdate {
                    again: e.newDiscreteStatesNeeded != 0,
                    terminate: e.terminateSimulation != 0,
                    nominals_changed: e.nominalsOfContinuousStatesChanged != 0,
                    values_changed: e.valuesOfContinuousStatesChanged != 0,
                    next_time: (e.nextEventTimeDefined != 0).then_some(e.nextEventTime),
                })
            }
            MeFns::V3(f) => {
                let (mut again, mut term, mut nom, mut val, mut def, mut next) = (0u8, 0u8, 0u8, 0u8, 0u8, 0.0f64);
                // SAFETY: live instance handle; six valid out-pointers (the flags are bytes:
                // any value other than 0 is read as "set").
                let s = unsafe {
                    (f.update_discrete_states)(self.c(), &mut again, &mut term, &mut nom, &mut val, &mut def, &mut next)
                };
                self.finish("fmi3UpdateDiscreteStates", s)?;
                Ok(DiscreteUpdate {
                    again: again != 0,
                    terminate: term != 0,
                    nominals_changed: nom != 0,
                    values_changed: val != 0,
                    next_time: (def != 0).then_some(next),
                })
            }
        }
    }

    /// `CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint = true)`: returns
    /// (`enterEventMode`, `terminateSimulation`).
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), Failure> {
        match self.me("fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep")? {
            MeFns::V2(f) => {
                let (mut ev, mut term) = (0, 0);
                // SAFETY: live instance handle; two valid `fmi2Boolean` out-pointers.
                let s = unsafe { (f.completed_integrator_step)(self.c(), 1, &mut ev, &mut term) };
                self.finish("fmi2CompletedIntegratorStep", s)?;
                Ok((ev != 0, term != 0))
            }
            MeFns::V3(f) => {
                let (mut ev, mut term) = (0u8, 0u8);
                // SAFETY: live instance handle; two valid `fmi3Boolean` byte out-pointers.
                let s = unsafe { (f.completed_integrator_step)(self.c(), 1, &mut ev, &mut term) };
                self.finish("fmi3CompletedIntegratorStep", s)?;
                Ok((ev != 0, term != 0))
            }
        }
    }

    /// `SetTime(t)`.
    pub fn set_time(&mut self, t: f64) -> Result<(), Failure> {
        let (name, s) = match self.me("fmi2SetTime", "fmi3SetTime")? {
            // SAFETY: live instance handle.
            MeFns::V2(f) => ("fmi2SetTime", unsafe { (f.set_time)(self.c(), t) }),
            // SAFETY: live instance handle.
            MeFns::V3(f) => ("fmi3SetTime", unsafe { (f.set_time)(self.c(), t) }),
        };
        self.finish(name, s)
    }

    /// `SetContinuousStates(x)`.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Failure> {
        let (name, f): (_, VecFn<*const f64>) = match self.me("fmi2SetContinuousStates", "fmi3SetContinuousStates")? {
            MeFns::V2(f) => ("fmi2SetContinuousStates", f.set_continuous_states),
            MeFns::V3(f) => ("fmi3SetContinuousStates", f.set_continuous_states),
        };
        // SAFETY: live instance handle; `x` holds `x.len()` doubles.
        let s = unsafe { f(self.c(), x.as_ptr(), x.len()) };
        self.finish(name, s)
    }

    fn get_vec(&mut self, which: u8, out: &mut [f64]) -> Result<(), Failure> {
        const NAMES: [(&str, &str); 4] = [
            ("fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"),
            ("fmi2GetEventIndicators", "fmi3GetEventIndicators"),
            ("fmi2GetContinuousStates", "fmi3GetContinuousStates"),
            ("fmi2GetNominalsOfContinuousStates", "fmi3GetNominalsOfContinuousStates"),
        ];
        let (v2, v3) = NAMES[(which as usize).min(3)];
        let (name, f): (_, VecFn<*mut f64>) = match (self.me(v2, v3)?, which) {
            (MeFns::V2(f), 0) => ("fmi2GetDerivatives", f.get_derivatives),
            (MeFns::V2(f), 1) => ("fmi2GetEventIndicators", f.get_event_indicators),
            (MeFns::V2(f), 2) => ("fmi2GetContinuousStates", f.get_continuous_states),
            (MeFns::V2(f), _) => ("fmi2GetNominalsOfContinuousStates", f.get_nominals),
            (MeFns::V3(f), 0) => ("fmi3GetContinuousStateDerivatives", f.get_derivatives),
            (MeFns::V3(f), 1) => ("fmi3GetEventIndicators", f.get_event_indicators),
            (MeFns::V3(f), 2) => ("fmi3GetContinuousStates", f.get_continuous_states),
            (MeFns::V3(f), _) => ("fmi3GetNominalsOfContinuousStates", f.get_nominals),
        };
        if out.is_empty() {
            return Ok(());
        }
        // SAFETY: live instance handle; `out` has room for `out.len()` doubles.
        let s = unsafe { f(self.c(), out.as_mut_ptr(), out.len()) };
        self.finish(name, s)
    }

    /// `GetDerivatives` / `GetContinuousStateDerivatives` into `out` (one per state).
    pub fn get_derivatives(&mut self, out: &mut [f64]) -> Result<(), Failure> {
        self.get_vec(0, out)
    }
    /// `GetEventIndicators` into `out` (one per event indicator).
    pub fn get_event_indicators(&mut self, out: &mut [f64]) -> Result<(), Failure> {
        self.get_vec(1, out)
    }
    /// `GetContinuousStates` into `out`.
    pub fn get_continuous_states(&mut self, out: &mut [f64]) -> Result<(), Failure> {
        self.get_vec(2, out)
    }
    /// `GetNominalsOfContinuousStates` into `out`.
    pub fn get_nominals(&mut self, out: &mut [f64]) -> Result<(), Failure> {
        self.get_vec(3, out)
    }
}
