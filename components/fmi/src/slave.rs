//! The safe Co-Simulation slave shared by FMI 2.0 and FMI 3.0: states,
//! allowed-state masks, and the mapping onto [`torsion_core::Instance`]. No
//! `unsafe` here; [`crate::ffi`] (FMI 2.0) and [`crate::ffi3`] (FMI 3.0) only
//! convert pointers to slices and call these methods.
//!
//! States (FMI 2.0 section 4.2.4 and FMI 3.0 section 4.2, as in the Modelica
//! Reference-FMUs; FMI 3.0 names in brackets):
//!
//! ```text
//! Instantiate ─► Instantiated ─EnterInitializationMode─► InitializationMode
//!                    ▲  (fmi2SetupExperiment)                 │ ExitInitializationMode
//!                    │                                        ▼
//!                  Reset ◄──────────── any state ───── StepComplete [Step Mode] ◄─► DoStep
//!                                                             │ Terminate
//!                                                             ▼
//!                                                         Terminated
//! any call that returns Error ─► Error (Get*, Reset, FreeInstance, the FMU-state functions only)
//! ```
//!
//! There is no asynchronous `fmi2DoStep`, so `StepInProgress`, `StepFailed` and
//! `StepCanceled` never occur; FMI 3.0's Event Mode, Configuration Mode, Clock
//! Activation Mode and Intermediate Update Mode are never entered
//! (`hasEventMode="false"`, no structural parameters, no clocks, no intermediate
//! update). A failed step returns Error and the slave enters `Error`, from which
//! a stored FMU state or Reset recovers.

use crate::config::FmuConfig;
use crate::fmustate::{check_against, SavedState};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use torsion_core::{Instance, ValueRef};

/// An FMI version: of an instance (which function set created it) and of an exported FMU.
pub use torsion_fmi_schema::FmiVersion;

/// Slave state (the FMI 3.0 Step Mode is `StepComplete`); each variant's value is its bit in
/// the allowed-state masks (the check of every call is one `and`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u32)]
pub enum State {
    /// After instantiation and after `Reset`.
    Instantiated = INSTANTIATED,
    /// Between `EnterInitializationMode` and `ExitInitializationMode`.
    InitializationMode = INIT_MODE,
    /// Initialized; `DoStep` is allowed (FMI 3.0 Step Mode).
    StepComplete = STEP_COMPLETE,
    /// After `Terminate`.
    Terminated = TERMINATED,
    /// A call returned Error; `Reset` or a stored FMU state recovers.
    Error = ERROR,
}

impl State {
    /// This state's bit in the allowed-state masks ([`INSTANTIATED`] ... [`ERROR`]).
    #[inline]
    pub fn bit(self) -> u32 {
        self as u32
    }
    /// The state's name in the standard of `api` (`StepComplete` / `Step Mode`).
    pub fn label(self, api: FmiVersion) -> &'static str {
        match (self, api) {
            (State::Instantiated, _) => "Instantiated",
            (State::InitializationMode, FmiVersion::Fmi2) => "InitializationMode",
            (State::InitializationMode, FmiVersion::Fmi3) => "Initialization Mode",
            (State::StepComplete, FmiVersion::Fmi2) => "StepComplete",
            (State::StepComplete, FmiVersion::Fmi3) => "Step Mode",
            (State::Terminated, _) => "Terminated",
            (State::Error, _) => "Error",
        }
    }
}

/// Mask bit of [`State::Instantiated`].
pub const INSTANTIATED: u32 = 1;
/// Mask bit of [`State::InitializationMode`].
pub const INIT_MODE: u32 = 2;
/// Mask bit of [`State::StepComplete`].
pub const STEP_COMPLETE: u32 = 4;
/// Mask bit of [`State::Terminated`].
pub const TERMINATED: u32 = 8;
/// Mask bit of [`State::Error`].
pub const ERROR: u32 = 16;
/// `StepInProgress` (FMI 2.0): never entered (no asynchronous steps).
pub const STEP_IN_PROGRESS: u32 = 32;
/// Event Mode (FMI 3.0): never entered (`hasEventMode="false"`).
pub const EVENT_MODE: u32 = 64;
const ALL: u32 = INSTANTIATED | INIT_MODE | STEP_COMPLETE | TERMINATED | ERROR;

/// Allowed-state masks of the FMI 2.0 functions (Reference-FMUs `MASK_fmi2*`).
pub mod mask {
    use super::*;
    /// `fmi2GetTypesPlatform` (not checked: the function takes no instance).
    pub const GET_TYPES_PLATFORM: u32 = ALL;
    /// `fmi2SetDebugLogging`.
    pub const SET_DEBUG_LOGGING: u32 = ALL;
    /// `fmi2FreeInstance` (not checked: an instance is freed in any state).
    pub const FREE_INSTANCE: u32 = ALL;
    /// `fmi2SetupExperiment`.
    pub const SETUP_EXPERIMENT: u32 = INSTANTIATED;
    /// `fmi2EnterInitializationMode`.
    pub const ENTER_INITIALIZATION_MODE: u32 = INSTANTIATED;
    /// `fmi2ExitInitializationMode`.
    pub const EXIT_INITIALIZATION_MODE: u32 = INIT_MODE;
    /// `fmi2Terminate`.
    pub const TERMINATE: u32 = STEP_COMPLETE;
    /// `fmi2Reset`.
    pub const RESET: u32 = ALL;
    /// `fmi2GetReal`, `fmi2GetInteger`, `fmi2GetBoolean`, `fmi2GetString`.
    pub const GET: u32 = INIT_MODE | STEP_COMPLETE | TERMINATED | ERROR;
    /// `fmi2SetReal`.
    pub const SET_REAL: u32 = INSTANTIATED | INIT_MODE | STEP_COMPLETE;
    /// `fmi2SetInteger`, `fmi2SetBoolean`, `fmi2SetString`.
    pub const SET_INTEGER: u32 = INSTANTIATED | INIT_MODE | STEP_COMPLETE;
    /// `fmi2GetFMUstate`, `fmi2SetFMUstate`, `fmi2FreeFMUstate` and the serialization functions.
    pub const FMU_STATE: u32 = ALL;
    /// `fmi2GetDirectionalDerivative` (then refused as unsupported).
    pub const DIRECTIONAL_DERIVATIVE: u32 = INIT_MODE | STEP_COMPLETE | TERMINATED | ERROR;
    /// `fmi2SetRealInputDerivatives` (then refused as unsupported).
    pub const SET_REAL_INPUT_DERIVATIVES: u32 = INSTANTIATED | INIT_MODE | STEP_COMPLETE;
    /// `fmi2GetRealOutputDerivatives` (then refused as unsupported).
    pub const GET_REAL_OUTPUT_DERIVATIVES: u32 = STEP_COMPLETE | TERMINATED | ERROR;
    /// `fmi2DoStep`.
    pub const DO_STEP: u32 = STEP_COMPLETE;
    /// `fmi2CancelStep`: never allowed, no step is ever in progress.
    pub const CANCEL_STEP: u32 = STEP_IN_PROGRESS;
    /// `fmi2GetStatus`, `fmi2GetRealStatus`, `fmi2GetIntegerStatus`, `fmi2GetBooleanStatus`, `fmi2GetStringStatus`.
    pub const GET_STATUS: u32 = STEP_COMPLETE | STEP_IN_PROGRESS | TERMINATED | ERROR;
}

/// Allowed-state masks of the FMI 3.0 Co-Simulation functions (Reference-FMUs
/// `MASK_fmi3*`, restricted to the states this FMU has). Functions of features
/// the FMU does not have are allowed everywhere and answer Error with the reason.
pub mod mask3 {
    use super::*;
    /// `fmi3SetDebugLogging`.
    pub const SET_DEBUG_LOGGING: u32 = ALL;
    /// `fmi3EnterInitializationMode`.
    pub const ENTER_INITIALIZATION_MODE: u32 = INSTANTIATED;
    /// `fmi3ExitInitializationMode`.
    pub const EXIT_INITIALIZATION_MODE: u32 = INIT_MODE;
    /// `fmi3Terminate`.
    pub const TERMINATE: u32 = STEP_COMPLETE;
    /// `fmi3Reset`.
    pub const RESET: u32 = ALL;
    /// `fmi3Get{Type}` of every variable type.
    pub const GET: u32 = INIT_MODE | STEP_COMPLETE | TERMINATED | ERROR;
    /// `fmi3Set{Type}` of every variable type.
    pub const SET: u32 = INSTANTIATED | INIT_MODE | STEP_COMPLETE;
    /// `fmi3GetFMUState`, `fmi3SetFMUState`, `fmi3FreeFMUState` and the serialization functions.
    pub const FMU_STATE: u32 = ALL;
    /// `fmi3DoStep`.
    pub const DO_STEP: u32 = STEP_COMPLETE;
    /// `fmi3EnterStepMode`: only from Event Mode, which is never entered.
    pub const ENTER_STEP_MODE: u32 = EVENT_MODE;
    /// The functions of features the FMU does not have (clocks, Event Mode, ...).
    pub const UNSUPPORTED: u32 = ALL;
}

/// One FMU instance.
pub struct Slave {
    /// The function set that created the instance.
    pub api: FmiVersion,
    /// The FMU's `resources/torsion.json`.
    pub cfg: FmuConfig,
    /// The FMU's `resources/` folder.
    pub resources: Option<PathBuf>,
    /// The block instance.
    pub inst: Instance,
    /// The FMI state.
    pub state: State,
    /// `startTime` of `fmi2SetupExperiment` / `fmi3EnterInitializationMode` (0 until given, and after `Reset`).
    pub t_start: f64,
    /// `loggingOn`: also log every call (category `logAll`).
    pub logging_on: bool,
    /// FMI 3.0 arrays: the value references declared in `modelDescription.xml`
    /// with the number of block variables each covers (`crate::arrays`).
    arrays: Vec<(ValueRef, usize)>,
}

type R<T> = Result<T, String>;

impl Slave {
    /// Instantiate after the ABI layer has read the resource location; `token` is
    /// the GUID (FMI 2.0) or instantiationToken (FMI 3.0) the importer passed.
    pub fn new(
        api: FmiVersion,
        name: &str,
        token: &str,
        cfg: FmuConfig,
        resources: Option<PathBuf>,
        logging_on: bool,
    ) -> R<Self> {
        if token != cfg.guid {
            let what = if api == FmiVersion::Fmi2 { "GUID" } else { "instantiationToken" };
            return Err(format!(
                "{what} mismatch: the importer passed {token}, resources/torsion.json of this FMU has {}",
                cfg.guid
            ));
        }
        let inst = cfg.instance(name, resources.as_deref())?;
        let arrays = match api {
            FmiVersion::Fmi2 => Vec::new(),
            FmiVersion::Fmi3 => {
                crate::arrays::groups(inst.spec()).iter().map(|g| (g.first as ValueRef, g.len)).collect()
            }
        };
        Ok(Slave { api, cfg, resources, inst, state: State::Instantiated, t_start: 0.0, logging_on, arrays })
    }

    /// Read `DIR/torsion.json` of an FMU's resources folder and instantiate.
    pub fn from_resources(api: FmiVersion, name: &str, token: &str, dir: &Path, logging_on: bool) -> R<Self> {
        let file = dir.join("torsion.json");
        let text = std::fs::read_to_string(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
        let cfg = FmuConfig::from_json(&text)?;
        Slave::new(api, name, token, cfg, Some(dir.to_path_buf()), logging_on)
    }

    /// Error unless the current state is in `mask`.
    #[inline]
    pub fn check(&self, func: &str, mask: u32) -> R<()> {
        if self.state.bit() & mask == 0 {
            return Err(self.illegal(func));
        }
        Ok(())
    }

    #[cold]
    #[inline(never)]
    fn illegal(&self, func: &str) -> String {
        format!("{func}: illegal call sequence: not allowed in state {}", self.state.label(self.api))
    }

    /// Start (and stop) time: `fmi2SetupExperiment` / `fmi3EnterInitializationMode`.
    pub fn setup_experiment(&mut self, func: &str, start: f64, stop: Option<f64>) -> R<()> {
        if !start.is_finite() {
            return Err(format!("{func}: startTime = {start} must be finite"));
        }
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                return Err(format!("{func}: stopTime = {s} must be finite and >= startTime = {start}"));
            }
        }
        self.t_start = start;
        Ok(())
    }

    /// `EnterInitializationMode` at [`Slave::t_start`].
    pub fn enter_initialization(&mut self) -> R<()> {
        self.inst.enter_initialization(self.t_start).map_err(|e| e.to_string())?;
        self.state = State::InitializationMode;
        Ok(())
    }

    /// `ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> R<()> {
        self.inst.exit_initialization().map_err(|e| e.to_string())?;
        self.state = State::StepComplete;
        Ok(())
    }

    /// `DoStep` from `t` (within `1e-9 max(|time|, 1)` of the FMU's time) by a finite `h > 0`.
    pub fn do_step(&mut self, func: &str, t: f64, h: f64) -> R<()> {
        let now = self.inst.time();
        if !t.is_finite() || (t - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(format!(
                "{func}: currentCommunicationPoint = {t} but the FMU is at t = {now} (restore an FMU state to go back)"
            ));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(format!("{func}: communicationStepSize = {h} must be finite and > 0"));
        }
        self.inst.do_step(t, h).map_err(|e| e.to_string())
    }

    /// `Terminate`.
    pub fn terminate(&mut self) -> R<()> {
        self.inst.terminate().map_err(|e| e.to_string())?;
        self.state = State::Terminated;
        Ok(())
    }

    /// `Reset`: back to [`State::Instantiated`] with the baked values re-applied.
    pub fn reset(&mut self) -> R<()> {
        self.inst.reset();
        self.t_start = 0.0;
        self.state = State::Instantiated;
        self.cfg.apply_values(&mut self.inst)
    }

    /// Real (FMI 3.0 Float64) values by block value reference.
    pub fn get_real(&mut self, vr: &[ValueRef], out: &mut [f64]) -> R<()> {
        self.inst.get_real(vr, out).map_err(|e| e.to_string())
    }
    /// Integer (FMI 3.0 Int32) values by block value reference.
    pub fn get_integer(&mut self, vr: &[ValueRef], out: &mut [i32]) -> R<()> {
        self.inst.get_integer(vr, out).map_err(|e| e.to_string())
    }
    /// Boolean values by block value reference.
    pub fn get_boolean(&mut self, vr: &[ValueRef], out: &mut [bool]) -> R<()> {
        self.inst.get_boolean(vr, out).map_err(|e| e.to_string())
    }
    /// Set Real (FMI 3.0 Float64) values by block value reference.
    pub fn set_real(&mut self, vr: &[ValueRef], v: &[f64]) -> R<()> {
        self.inst.set_real(vr, v).map_err(|e| e.to_string())
    }
    /// Set Integer (FMI 3.0 Int32) values by block value reference.
    pub fn set_integer(&mut self, vr: &[ValueRef], v: &[i32]) -> R<()> {
        self.inst.set_integer(vr, v).map_err(|e| e.to_string())
    }
    /// Set Boolean values by block value reference.
    pub fn set_boolean(&mut self, vr: &[ValueRef], v: &[bool]) -> R<()> {
        self.inst.set_boolean(vr, v).map_err(|e| e.to_string())
    }

    /// FMI 3.0: the value reference of the independent variable `time` (one past the block's variables).
    pub fn time_vr(&self) -> ValueRef {
        self.inst.spec().vars.len() as ValueRef
    }

    /// FMI 3.0: the number of values behind the declared value reference `v` (`None`: not declared).
    fn len_of(&self, v: ValueRef) -> Option<usize> {
        if v == self.time_vr() {
            return Some(1);
        }
        self.arrays.binary_search_by_key(&v, |a| a.0).ok().map(|i| self.arrays[i].1)
    }

    /// FMI 3.0: the block value references behind declared value references
    /// `vr` (an array covers consecutive block variables), checked against the
    /// `n_values` the importer announced; `time` is refused (read-only, [`Slave::get_float64`]).
    pub fn expand(&self, func: &str, vr: &[ValueRef], n_values: usize) -> R<Vec<ValueRef>> {
        let mut out = Vec::with_capacity(n_values);
        for &v in vr {
            match self.len_of(v) {
                Some(_) if v == self.time_vr() => {
                    return Err(format!(
                        "{func}: value reference {v} is the independent variable time, which can only be read (fmi3GetFloat64)"
                    ))
                }
                Some(n) => out.extend((0..n as ValueRef).map(|k| v + k)),
                None => {
                    let owner = self.arrays.iter().find(|a| v > a.0 && (v - a.0) < a.1 as ValueRef);
                    return Err(match owner {
                        Some(a) => format!(
                            "{func}: value reference {v} is not declared: it is element {} of the array with value reference {} ({} elements)",
                            v - a.0 + 1,
                            a.0,
                            a.1
                        ),
                        None => format!(
                            "{func}: unknown value reference {v} (the {} FMU declares value references 0 to {}, {} being time)",
                            self.cfg.kind,
                            self.time_vr(),
                            self.time_vr()
                        ),
                    });
                }
            }
        }
        if out.len() != n_values {
            return Err(format!(
                "{func}: nValues = {n_values}, but the {} value references given hold {} values",
                vr.len(),
                out.len()
            ));
        }
        Ok(out)
    }

    /// FMI 3.0 `fmi3GetFloat64`: block variables through [`Slave::expand`], `time` as the instance's time.
    pub fn get_float64(&mut self, func: &str, vr: &[ValueRef], out: &mut [f64]) -> R<()> {
        let t = self.time_vr();
        if !vr.contains(&t) {
            let vrs = self.expand(func, vr, out.len())?;
            return self.get_real(&vrs, out);
        }
        for &v in vr.iter().filter(|&&v| self.len_of(v).is_none()) {
            self.expand(func, &[v], 0)?; // the error naming `v`
        }
        let total: usize = vr.iter().map(|&v| self.len_of(v).unwrap_or(0)).sum();
        if total != out.len() {
            return Err(format!(
                "{func}: nValues = {}, but the {} value references given hold {total} values",
                out.len(),
                vr.len()
            ));
        }
        let mut k = 0;
        for &v in vr {
            if v == t {
                out[k] = self.inst.time();
                k += 1;
            } else {
                let vrs = self.expand(func, &[v], self.len_of(v).unwrap_or(0))?;
                self.get_real(&vrs, &mut out[k..k + vrs.len()])?;
                k += vrs.len();
            }
        }
        Ok(())
    }

    /// FMI 3.0 `fmi3GetInt32`: block variables through [`Slave::expand`].
    pub fn get_int32(&mut self, func: &str, vr: &[ValueRef], out: &mut [i32]) -> R<()> {
        let vrs = self.expand(func, vr, out.len())?;
        self.get_integer(&vrs, out)
    }

    /// The block has no variables of the type named `ty`: any value reference is an error.
    pub fn none_of_type(&self, func: &str, ty: &str, vr: &[ValueRef]) -> R<()> {
        match vr.first() {
            None => Ok(()),
            Some(v) => Err(format!(
                "{func}: value reference {v} is not a {ty} variable ({} has no {ty} variables)",
                self.cfg.kind
            )),
        }
    }

    /// `GetFMUstate`: an owned copy of the instance and the slave state.
    pub fn save(&mut self) -> R<SavedState> {
        Ok(SavedState {
            api: self.api,
            guid: self.cfg.guid.clone(),
            state: self.state,
            t_start: self.t_start,
            snapshot: self.inst.snapshot().map_err(|e| format!("the block could not hand out its state: {e}"))?,
        })
    }

    /// Check that `s` can be restored into this instance ([`crate::fmustate::check_against`]).
    pub fn check_state(&self, s: &SavedState) -> R<()> {
        check_against(s, self.api, &self.cfg.kind, &self.cfg.guid, self.inst.spec())
    }

    /// Restore `s` after [`Slave::check_state`]; if the block rejects it, the instance is left as it was.
    pub fn restore(&mut self, s: &SavedState) -> R<()> {
        self.check_state(s)?;
        let before = self.inst.snapshot().map_err(|e| format!("the block could not hand out its state: {e}"))?;
        if let Err(e) = self.inst.restore(&s.snapshot) {
            let _ = self.inst.restore(&before);
            return Err(format!("the FMU state was rejected by the block: {e}"));
        }
        self.state = s.state;
        self.t_start = s.t_start;
        Ok(())
    }
}
