//! Model Exchange FMUs (FMI 2.0 and 3.0) as torsion blocks, solved by [diffsol].
//!
//! An ME FMU gives the right-hand side `ẋ = f(t, x, u)` of its continuous states, its
//! event indicators `z(t, x, u)` and its discrete behaviour; the importer owns the
//! integrator. [`MeBlock`] drives one instance through the calling sequence of FMI 2.0.4
//! §3.2.3 (FMI 3.0.2 §3.2 is the same with renamed functions):
//!
//! | `Block` call       | FMU calls |
//! |--------------------|-----------|
//! | construction       | instantiate (Model Exchange) |
//! | `initialize(t0)`   | (reset) · FMI 2 `SetupExperiment` · set parameters and inputs · enter / exit initialization · **initial event iteration** · enter continuous-time mode · get states, nominals, outputs |
//! | `evaluate(t)`      | set the inputs if any changed · get the outputs and locals |
//! | `do_step(t, h)`    | set the inputs if any changed (an indicator that changes sign by it is an event at `t`) · integrate `t → t + h` with the events below · set time and states at `t + h` · get the outputs and locals |
//! | `state` / `set_state` | the block's time, states and next time event, and the FMU state (serialized when possible) |
//! | drop               | terminate (if initialized) · free instance |
//!
//! Inside `do_step` the inputs are held (zero-order hold over the communication interval).
//! The solver integrates `ẋ = f` (every right-hand-side evaluation is `SetTime`,
//! `SetContinuousStates`, `GetDerivatives`) from the current time to the next stop: the
//! end of the interval, the FMU's next time event (`nextEventTime`), or `max_step` ahead.
//! Events:
//! - **time events**: the solver stops exactly at `nextEventTime`;
//! - **state events**: diffsol's root finder watches the event indicators for a sign
//!   change between steps and locates it on the step's interpolant to `100 ε (|t| + |h|)`
//!   (far below the requested tolerance); the FMU then sees the state at that time;
//! - **step events**: after each accepted step, `CompletedIntegratorStep` (unless the FMU
//!   declares it not needed) may ask for event mode.
//!
//! At an event: `EnterEventMode`, `NewDiscreteStates` / `UpdateDiscreteStates` until no new
//! discrete states are needed (at most [`MAX_EVENT_ITERATIONS`] rounds), `EnterContinuousTimeMode`,
//! new states if `valuesOfContinuousStatesChanged`, new nominals if they changed, and the
//! solver restarts from the new state (BDF at order 1: the right-hand side may have changed
//! discontinuously). A `terminateSimulation` ends the run cleanly at that time (`BlockError::Terminated`),
//! as a Co-Simulation FMU's request does.
//!
//! Between events `tsit45` keeps one diffsol solver across communication intervals (its problem
//! reaches the FMU through the instance handle the block shares with it); `bdf` starts one per
//! interval from the kept solver state (why: `solve::Solver`).
//!
//! Error control: per state `|e_i| ≤ rtol·|x_i| + atol·nominal_i` (diffsol's weighted RMS norm).
//! The Jacobian the implicit methods need is made by forward differences of the FMU's
//! derivatives (`n + 1` evaluations per Jacobian; diffsol reuses it over many steps).
//!
//! [diffsol]: https://docs.rs/diffsol
#![deny(unsafe_code)] // `abi` is the one submodule that allows it

pub mod abi;
mod solve;

pub use abi::DiscreteUpdate;

use crate::abi::{Failure, RawInstance};
use crate::fmu::{Fmu, InstanceOptions};
use crate::model::ValueKind;
use crate::FmuError;
use std::cell::RefCell;
use std::sync::{Arc, Mutex, MutexGuard};
use torsion_core::log::{Level, LogRecord};
use torsion_core::{Block, BlockError, BlockSpec, Causality, Variability};

/// Rounds of `NewDiscreteStates` one event may take before it is an error.
pub const MAX_EVENT_ITERATIONS: usize = 1000;

/// Solver states one instance keeps for its snapshots (each [`Block::state`] keeps one, until
/// the instance is dropped): at most this many, and at most [`MAX_KEPT_SOLVER_BYTES`] together.
pub const MAX_KEPT_SOLVER_STATES: usize = 1024;

/// Memory the kept solver states of one instance may take together, estimated as
/// [`SOLVER_STATE_VALUES`] values of 8 bytes per continuous state each.
pub const MAX_KEPT_SOLVER_BYTES: usize = 256 << 20;

/// Values per continuous state in one solver state (upper bound: BDF's history of the
/// highest order 5 is 7 columns; states, derivatives and the step's work vectors).
pub const SOLVER_STATE_VALUES: usize = 16;

/// The integration methods (diffsol's, both with error control and dense output).
///
/// Both control the local error of each step (`|e_i| ≤ rtol·|x_i| + atol_i` in diffsol's weighted
/// RMS norm, as CVODE and `ode15s` do); the global error is the sum of the local errors carried
/// along. The two methods offered are the ones whose global error stays within 10× the
/// tolerance on the test problems (docs/fmi.md, "Accuracy"): diffsol's SDIRK methods
/// (ESDIRK3(4), TR-BDF2) advance their lower-order solution, so their global error grows as
/// `rtol^{p/(p+1)}` (p = 3, 2) and reached 10²–10⁴× the tolerance at `rtol` = 1e-6; they are not offered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Variable-order (1–5) variable-step BDF (NDF form, as MATLAB's `ode15s`): stiff problems.
    #[default]
    Bdf,
    /// Tsitouras 5(4): explicit Runge–Kutta pair (as `ode45`/`rk45`): non-stiff problems.
    Tsit45,
}

impl Method {
    /// Every method, in the order of [`Method::names`].
    pub const ALL: [Method; 2] = [Method::Bdf, Method::Tsit45];

    /// The name in scripts and system descriptions.
    pub fn name(self) -> &'static str {
        match self {
            Method::Bdf => "bdf",
            Method::Tsit45 => "tsit45",
        }
    }

    /// The method named `s`.
    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == s)
    }

    /// The names, for messages: `"bdf", "tsit45"`.
    pub fn names() -> String {
        Method::ALL.map(|m| format!("\"{}\"", m.name())).join(", ")
    }
}

/// How a Model Exchange FMU is solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// The method (default BDF).
    pub method: Method,
    /// Relative tolerance, `(0, 1)` (default 1e-6).
    pub rtol: f64,
    /// Absolute tolerance, scaled per state by its `nominal`, `> 0` (default 1e-8).
    pub atol: f64,
    /// Largest step the solver may take \[s\], `> 0` (default: none).
    pub max_step: Option<f64>,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions { method: Method::Bdf, rtol: 1e-6, atol: 1e-8, max_step: None }
    }
}

impl SolverOptions {
    /// Check the ranges: one message naming the option, its value and the allowed range.
    pub fn check(&self) -> Result<(), String> {
        if !(self.rtol > 0.0 && self.rtol < 1.0) {
            return Err(format!("rtol = {} is outside the allowed range (0, 1)", self.rtol));
        }
        if !(self.atol > 0.0 && self.atol.is_finite()) {
            return Err(format!("atol = {} is outside the allowed range (0, inf)", self.atol));
        }
        if let Some(h) = self.max_step {
            if !(h > 0.0 && h.is_finite()) {
                return Err(format!("max_step = {h} s is outside the allowed range (0, inf) s"));
            }
        }
        Ok(())
    }
}

/// Counters of one instance's solution (since `initialize`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MeStats {
    /// Accepted solver steps.
    pub steps: u64,
    /// Right-hand-side evaluations (`GetDerivatives`), Jacobian columns included.
    pub rhs_evals: u64,
    /// Time events handled (`nextEventTime` reached).
    pub time_events: u64,
    /// State events handled (an event indicator changed sign).
    pub state_events: u64,
    /// Step events handled (`CompletedIntegratorStep` asked for event mode).
    pub step_events: u64,
    /// Solver (re)starts: the first, and one after each event.
    pub restarts: u64,
}

/// Variables of one C type exchanged in one call: (type, FMU value references, rows).
type Group = (ValueKind, Vec<u32>, Vec<usize>);

fn group(fmu: &Fmu, rows: impl Iterator<Item = usize>) -> Vec<Group> {
    let mut out: Vec<Group> = Vec::new();
    for i in rows {
        let m = fmu.var_map()[i];
        if let Some(g) = out.iter_mut().find(|g| g.0 == m.kind) {
            g.1.push(m.fmi_vr);
            g.2.push(i);
        } else {
            out.push((m.kind, vec![m.fmi_vr], vec![i]));
        }
    }
    out
}

fn send(raw: &mut RawInstance, gs: &[Group], v: &[f64], buf: &mut Vec<f64>) -> Result<(), Failure> {
    for (kind, vrs, rows) in gs {
        buf.clear();
        buf.extend(rows.iter().map(|&i| v[i]));
        raw.set(*kind, vrs, buf)?;
    }
    Ok(())
}

fn fetch(raw: &mut RawInstance, gs: &[Group], v: &mut [f64], buf: &mut Vec<f64>) -> Result<(), Failure> {
    for (kind, vrs, rows) in gs {
        buf.clear();
        buf.resize(rows.len(), 0.0);
        raw.get(*kind, vrs, buf)?;
        for (&x, &i) in buf.iter().zip(rows) {
            v[i] = x;
        }
    }
    Ok(())
}

/// The continuous part of an instance between communication points.
#[derive(Debug, Clone, Default)]
pub(crate) struct Continuous {
    /// Time of `x` \[s\].
    pub t: f64,
    /// The continuous states at `t`.
    pub x: Vec<f64>,
    /// Absolute tolerance per state (`atol · nominal`).
    pub atol: Vec<f64>,
    /// The event indicators at `t` (after the last event or step).
    pub z: Vec<f64>,
    /// The FMU's next time event.
    pub next_event: Option<f64>,
}

/// One Model Exchange FMU instance as a torsion [`Block`] (see the module doc).
pub struct MeBlock {
    fmu: Arc<Fmu>,
    name: String,
    /// The instance, shared with the running solver's operators.
    raw: Arc<Mutex<RawInstance>>,
    opts: SolverOptions,
    stepping: bool,
    failed: bool,
    needs_step_call: bool,
    inputs: Vec<Group>,
    input_rows: Vec<usize>,
    /// Inputs as last sent (bit patterns; `None` = send at the next chance).
    sent: Option<Vec<u64>>,
    tunables: Vec<Group>,
    settable: Vec<usize>,
    outs: Vec<Group>,
    buf: Vec<f64>,
    nominals: Vec<f64>,
    cont: Continuous,
    /// The solver to continue with, or the state to start one from.
    solver: solve::Solver,
    /// Solver states of snapshots (a snapshot refers to one by index).
    kept: RefCell<Vec<Option<solve::Saved>>>,
    stats: MeStats,
}

impl Fmu {
    /// A Model Exchange instance (the FMU opened with [`Fmu::open_as`]`(…, ModelExchange)`)
    /// solved with `solver`.
    pub fn me_block(
        self: &Arc<Self>,
        name: &str,
        opt: &InstanceOptions,
        solver: &SolverOptions,
    ) -> Result<MeBlock, FmuError> {
        let bad = |why: String| FmuError::Description { path: self.path().to_path_buf(), what: why };
        let Some(me) = self.description().me.as_ref().filter(|_| self.lib.me.is_some()) else {
            return Err(bad("the FMU was not opened for Model Exchange (Fmu::open_as with ModelExchange)".into()));
        };
        solver.check().map_err(|e| bad(format!("solver option {e}")))?;
        let (nominals, nz) = (me.nominals.clone(), me.event_indicators);
        let needs_step_call = me.needs_completed_integrator_step;
        let raw = self.raw_instance(name, opt)?;
        let spec = self.spec();
        let rows = |c: Causality| (0..spec.vars.len()).filter(move |&i| spec.vars[i].causality == c);
        let input_rows: Vec<usize> = rows(Causality::Input).collect();
        let locals = rows(Causality::Local).filter(|&i| spec.vars[i].variability != Variability::Fixed);
        let tunables = rows(Causality::Parameter).filter(|&i| spec.vars[i].variability == Variability::Tunable);
        let settable = (0..spec.vars.len())
            .filter(|&i| matches!(spec.vars[i].causality, Causality::Parameter | Causality::Input))
            .collect();
        let n = nominals.len();
        Ok(MeBlock {
            inputs: group(self, input_rows.iter().copied()),
            input_rows,
            sent: None,
            tunables: group(self, tunables),
            settable,
            outs: group(self, rows(Causality::Output).chain(locals)),
            buf: Vec::new(),
            cont: Continuous {
                x: vec![0.0; n],
                atol: nominals.iter().map(|&s| solver.atol * s).collect(),
                z: vec![0.0; nz],
                ..Continuous::default()
            },
            nominals,
            needs_step_call,
            solver: solve::Solver::Restart,
            kept: RefCell::new(Vec::new()),
            stats: MeStats::default(),
            opts: *solver,
            stepping: false,
            failed: false,
            name: name.to_string(),
            raw: Arc::new(Mutex::new(raw)),
            fmu: self.clone(),
        })
    }
}

/// The instance (a poisoned lock still holds a usable instance: the panicking call is reported
/// by its own result).
fn guard(m: &Mutex<RawInstance>) -> MutexGuard<'_, RawInstance> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

fn lock(l: &Option<std::sync::Mutex<()>>) -> Option<std::sync::MutexGuard<'_, ()>> {
    l.as_ref().map(|l| l.lock().unwrap_or_else(|p| p.into_inner()))
}

/// Why a step ended early or failed.
pub(crate) enum Stop {
    /// An FMU call failed.
    Call(Failure),
    /// The FMU asked to terminate at this time.
    Terminate(f64),
    /// The solver failed: its message and the time.
    Solver(String, f64),
}

impl From<Failure> for Stop {
    fn from(f: Failure) -> Self {
        Stop::Call(f)
    }
}

impl MeBlock {
    /// The FMU this instance belongs to.
    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }
    /// The solver options.
    pub fn options(&self) -> &SolverOptions {
        &self.opts
    }
    /// Counters since the last `initialize`.
    pub fn stats(&self) -> MeStats {
        self.stats
    }
    /// The continuous states at the last communication point (FMU order).
    pub fn states(&self) -> &[f64] {
        &self.cont.x
    }
    /// The FMU's next time event, if it announced one.
    pub fn next_event_time(&self) -> Option<f64> {
        self.cont.next_event
    }

    fn error(&self, s: Stop, t: f64) -> BlockError {
        let model = self.fmu.model_name();
        let last = guard(&self.raw).log().last_message();
        BlockError::Other(match s {
            Stop::Call(f) => format!("FMU {model}: {} {} at t = {t} s; last log message: {last}", f.function, f.outcome),
            Stop::Terminate(te) => format!(
                "FMU {model}: the FMU asked to terminate the simulation at t = {te} s (terminateSimulation); last log message: {last}"
            ),
            Stop::Solver(why, te) => format!(
                "FMU {model}: the {} solver failed at t = {te} s (rtol = {}, atol = {}): {why}",
                self.opts.method.name(),
                self.opts.rtol,
                self.opts.atol
            ),
        })
    }

    /// Estimated bytes of one kept solver state ([`SOLVER_STATE_VALUES`] values per state).
    fn solver_state_bytes(&self) -> usize {
        8 * SOLVER_STATE_VALUES * self.cont.x.len().max(1)
    }

    /// How many solver states this instance may keep ([`MAX_KEPT_SOLVER_STATES`], fewer when
    /// they would take more than [`MAX_KEPT_SOLVER_BYTES`]).
    fn kept_limit(&self) -> usize {
        MAX_KEPT_SOLVER_STATES.min(MAX_KEPT_SOLVER_BYTES / self.solver_state_bytes()).max(1)
    }

    fn push_inputs(&mut self, v: &[f64]) -> Result<bool, Failure> {
        let now: Vec<u64> = self.input_rows.iter().map(|&i| v[i].to_bits()).collect();
        if self.sent.as_ref() == Some(&now) {
            return Ok(false);
        }
        send(&mut guard(&self.raw), &self.inputs, v, &mut self.buf)?;
        self.sent = Some(now);
        Ok(true)
    }
}

/// The event iteration at the FMU's current time and states (module doc): returns whether
/// the continuous states changed. `stats` counts nothing here; the caller knows the kind.
pub(crate) fn event_iteration(
    raw: &mut RawInstance,
    cont: &mut Continuous,
    nominals: &mut [f64],
    atol: f64,
    initial: bool,
) -> Result<bool, Stop> {
    if !initial {
        raw.enter_event_mode()?;
    }
    let mut changed = false;
    let mut rounds = 0;
    loop {
        let u = raw.new_discrete_states()?;
        if u.terminate {
            return Err(Stop::Terminate(cont.t));
        }
        changed |= u.values_changed;
        if u.nominals_changed && !nominals.is_empty() {
            raw.get_nominals(nominals)?;
            for (a, &s) in cont.atol.iter_mut().zip(nominals.iter()) {
                *a = atol * if s.is_finite() && s > 0.0 { s } else { 1.0 };
            }
        }
        cont.next_event = u.next_time.filter(|te| te.is_finite());
        rounds += 1;
        if !u.again {
            break;
        }
        if rounds >= MAX_EVENT_ITERATIONS {
            return Err(Stop::Call(Failure {
                function: "event iteration",
                outcome: format!(
                    "did not end: newDiscreteStatesNeeded is still set after {MAX_EVENT_ITERATIONS} rounds (the limit)"
                ),
                fatal: false,
            }));
        }
    }
    raw.enter_continuous_time_mode()?;
    if changed || initial {
        raw.get_continuous_states(&mut cont.x)?;
    }
    raw.get_event_indicators(&mut cont.z)?;
    Ok(changed)
}

impl Block for MeBlock {
    fn spec(&self) -> &BlockSpec {
        self.fmu.spec()
    }

    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        if !self.stepping || self.tunables.is_empty() {
            return Ok(());
        }
        let _g = lock(&self.fmu.call_lock);
        let r = send(&mut guard(&self.raw), &self.tunables, v, &mut self.buf);
        drop(_g);
        if let Err(f) = r {
            self.failed = true;
            return Err(self.error(Stop::Call(f), self.cont.t));
        }
        // A tunable parameter may change the right-hand side: the solver restarts.
        self.solver = solve::Solver::Restart;
        Ok(())
    }

    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let _g = lock(&self.fmu.call_lock);
        let map = self.fmu.var_map();
        let spec = self.fmu.spec();
        let rows: Vec<usize> =
            self.settable.iter().copied().filter(|&i| map[i].has_start || v[i] != spec.vars[i].start).collect();
        let sets = group(&self.fmu, rows.into_iter());
        let mut held = guard(&self.raw);
        let raw = &mut *held;
        self.cont.t = t0;
        let r = (|| {
            if self.stepping || self.failed {
                raw.reset()?;
            }
            raw.setup_experiment(t0, None)?;
            send(raw, &sets, v, &mut self.buf)?;
            raw.enter_init(t0, None)?;
            raw.exit_init()?;
            event_iteration(raw, &mut self.cont, &mut self.nominals, self.opts.atol, true)?;
            fetch(raw, &self.outs, v, &mut self.buf)?;
            Ok(())
        })();
        drop(held);
        drop(_g);
        if let Err(s) = r {
            self.failed = true;
            return Err(self.error(s, t0));
        }
        self.stepping = true;
        self.failed = false;
        self.solver = solve::Solver::Restart;
        self.stats = MeStats::default();
        self.sent = Some(self.input_rows.iter().map(|&i| v[i].to_bits()).collect());
        Ok(())
    }

    fn evaluate(&mut self, t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        if !self.stepping || self.failed {
            return Ok(());
        }
        let fmu = self.fmu.clone();
        let _g = lock(&fmu.call_lock);
        let r = self.push_inputs(v).and_then(|_| fetch(&mut guard(&self.raw), &self.outs, v, &mut self.buf));
        drop(_g);
        r.map_err(|f| {
            self.failed = true;
            self.error(Stop::Call(f), t)
        })
    }

    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        if !self.stepping || self.failed {
            return Err(BlockError::Other(format!(
                "FMU {}: do_step at t = {t} s: the instance is not initialized or an earlier call failed",
                self.fmu.model_name()
            )));
        }
        let fmu = self.fmu.clone();
        let _g = lock(&fmu.call_lock);
        let r = self.push_inputs(v).map_err(Stop::from).and_then(|inputs_changed| {
            let ctx = solve::Ctx {
                inputs_changed,
                opts: &self.opts,
                needs_step_call: self.needs_step_call,
                nominals: &mut self.nominals,
                stats: &mut self.stats,
                saved: &mut self.solver,
            };
            solve::advance(&self.raw, &mut self.cont, ctx, t + h)?;
            fetch(&mut guard(&self.raw), &self.outs, v, &mut self.buf)?;
            Ok(())
        });
        if let Err(Stop::Terminate(te)) = r {
            // A clean end (BlockError::Terminated): the outputs at the time the FMU stopped.
            let fetched = fetch(&mut guard(&self.raw), &self.outs, v, &mut self.buf);
            drop(_g);
            self.failed = true;
            return Err(match fetched {
                Ok(()) => BlockError::Terminated {
                    t: te,
                    reason: format!("FMU {} asked to terminate the simulation (terminateSimulation)", fmu.model_name()),
                },
                Err(f) => self.error(Stop::Call(f), te),
            });
        }
        drop(_g);
        if let Err(s) = r {
            self.failed = true;
            let te = self.cont.t;
            return Err(self.error(s, te));
        }
        Ok(())
    }

    /// `[stepping, t, next event (NaN: none), n, x…, solver, tag, …]`: `solver` is the index
    /// of the solver's state kept inside the block (history, step size: a restored run takes
    /// the same steps; NaN when the next step restarts the solver anyway), at most
    /// [`MAX_KEPT_SOLVER_STATES`] per instance (fewer for large state vectors:
    /// [`MAX_KEPT_SOLVER_BYTES`]); the FMU state after the tag as [`crate::FmuBlock`] writes it:
    /// 1 = serialized (`len`, 4 bytes per value), 2 = kept inside the instance (its index),
    /// 0 = the FMU cannot get and set its state.
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        out.push(f64::from(u8::from(self.stepping)));
        out.push(self.cont.t);
        out.push(self.cont.next_event.unwrap_or(f64::NAN));
        out.push(self.cont.x.len() as f64);
        out.extend_from_slice(&self.cont.x);
        let mut kept = self.kept.borrow_mut();
        let limit = self.kept_limit();
        let saved = self.solver.saved();
        if saved.is_none() {
            // The next step restarts the solver anyway: nothing to keep.
            out.push(f64::NAN);
        } else if kept.len() >= limit {
            return Err(BlockError::Other(format!(
                "FMU {}: snapshot refused: an instance keeps at most {limit} solver states for its snapshots \
                 (the limit: {MAX_KEPT_SOLVER_STATES} states and {} MiB, {} bytes each for {} continuous states), \
                 and {} are kept",
                self.fmu.model_name(),
                MAX_KEPT_SOLVER_BYTES >> 20,
                self.solver_state_bytes(),
                self.cont.x.len(),
                kept.len()
            )));
        } else {
            kept.push(saved);
            out.push((kept.len() - 1) as f64);
        }
        drop(kept);
        if !self.fmu.description().cs.can_get_and_set_state {
            out.push(0.0);
            return Ok(());
        }
        let fmu = self.fmu.clone();
        let _g = lock(&fmu.call_lock);
        let mut raw = guard(&self.raw);
        let r = if raw.can_serialize() {
            raw.state_bytes().map(|b| {
                out.push(1.0);
                out.push(b.len() as f64);
                out.extend(b.chunks(4).map(|c| {
                    let mut w = [0u8; 4];
                    w[..c.len()].copy_from_slice(c);
                    f64::from(u32::from_le_bytes(w))
                }));
            })
        } else {
            raw.keep_state().map(|i| {
                out.push(2.0);
                out.push(i as f64);
            })
        };
        drop(raw);
        r.map_err(|f| self.error(Stop::Call(f), self.cont.t))
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        let model = self.fmu.model_name().to_string();
        let bad = || BlockError::Other(format!("FMU {model}: the snapshot is not one of this instance"));
        let n = self.cont.x.len();
        if s.len() < 6 + n || s[3] != n as f64 {
            return Err(BlockError::BadState { expected: 6 + n, got: s.len() });
        }
        let solver = match s[4 + n] {
            i if i.is_nan() => None,
            i => self.kept.borrow().get(i as usize).cloned().ok_or_else(bad)?,
        };
        let tail = &s[5 + n..];
        let r = match (tail[0], tail.get(1).copied()) {
            (0.0, _) => {
                return Err(BlockError::Other(format!(
                    "FMU {model}: snapshots are not possible for this instance: the FMU declares \
                     canGetAndSetFMUstate=\"false\""
                )))
            }
            (1.0, Some(len)) => {
                let len = len as usize;
                if tail.len() != 2 + len.div_ceil(4) {
                    return Err(BlockError::BadState { expected: 5 + n + 2 + len.div_ceil(4), got: s.len() });
                }
                let mut bytes: Vec<u8> = tail[2..].iter().flat_map(|&x| (x as u32).to_le_bytes()).collect();
                bytes.truncate(len);
                let _g = lock(&self.fmu.call_lock);
                guard(&self.raw).set_state_bytes(&bytes)
            }
            (2.0, Some(i)) => {
                let _g = lock(&self.fmu.call_lock);
                guard(&self.raw).restore_kept(i as usize)
            }
            _ => return Err(bad()),
        };
        if let Err(f) = r {
            self.failed = true;
            return Err(self.error(Stop::Call(f), s[1]));
        }
        self.stepping = s[0] != 0.0;
        self.failed = false;
        self.cont.t = s[1];
        self.cont.next_event = Some(s[2]).filter(|x| !x.is_nan());
        self.cont.x.copy_from_slice(&s[4..4 + n]);
        self.solver = solver.map_or(solve::Solver::Restart, solve::Solver::From);
        self.sent = None;
        let _g = lock(&self.fmu.call_lock);
        let r = guard(&self.raw).get_event_indicators(&mut self.cont.z);
        r.map_err(|f| self.error(Stop::Call(f), s[1]))
    }
}

impl Drop for MeBlock {
    fn drop(&mut self) {
        // The running solver's operators share the instance: the block is its one owner again.
        self.solver = solve::Solver::Restart;
        let _g = lock(&self.fmu.call_lock);
        if self.stepping {
            let mut raw = guard(&self.raw);
            if let Err(f) = raw.terminate() {
                raw.log().sink.record(LogRecord {
                    instance: self.name.clone(),
                    category: "torsion".into(),
                    level: Level::Warning,
                    message: format!("{} {} while dropping the instance", f.function, f.outcome),
                });
            }
        }
        drop(_g);
        self.fmu.release(&self.name);
    }
}

/// Which interface of an FMU an instance uses (`interface` in scripts and system descriptions).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Interface {
    /// Co-Simulation when the FMU has it, else Model Exchange with the default solver.
    #[default]
    Default,
    /// `"co-simulation"`: the FMU's own solver.
    CoSimulation,
    /// `"model-exchange"`: torsion's solver with these options.
    ModelExchange(SolverOptions),
}

/// The interface options as written (`interface`, `solver`, `rtol`, `atol`, `max_step`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InterfaceText {
    /// `"co-simulation"` or `"model-exchange"`.
    pub interface: Option<String>,
    /// A [`Method`] name.
    pub solver: Option<String>,
    /// Relative tolerance.
    pub rtol: Option<f64>,
    /// Absolute tolerance (times each state's nominal).
    pub atol: Option<f64>,
    /// Largest solver step \[s\].
    pub max_step: Option<f64>,
}

impl Interface {
    /// Read the options: unknown names and out-of-range values are one message naming the
    /// option, the value and what is allowed. Solver options without `interface` ask for
    /// Model Exchange.
    pub fn parse(o: &InterfaceText) -> Result<Interface, String> {
        let solver_given = o.solver.is_some() || o.rtol.is_some() || o.atol.is_some() || o.max_step.is_some();
        let me = match o.interface.as_deref() {
            None => solver_given,
            Some("model-exchange") => true,
            Some("co-simulation") if solver_given => {
                return Err("solver, rtol, atol and max_step are options of interface \"model-exchange\", \
                            not of \"co-simulation\" (a Co-Simulation FMU brings its own solver)"
                    .into())
            }
            Some("co-simulation") => false,
            Some(other) => {
                return Err(format!(
                    "interface = \"{other}\" is unknown; allowed: \"co-simulation\", \"model-exchange\""
                ))
            }
        };
        if !me {
            return Ok(if o.interface.is_some() { Interface::CoSimulation } else { Interface::Default });
        }
        let d = SolverOptions::default();
        let method = match o.solver.as_deref() {
            None => d.method,
            Some(s) => {
                Method::parse(s).ok_or_else(|| format!("solver = \"{s}\" is unknown; allowed: {}", Method::names()))?
            }
        };
        let s = SolverOptions {
            method,
            rtol: o.rtol.unwrap_or(d.rtol),
            atol: o.atol.unwrap_or(d.atol),
            max_step: o.max_step.or(d.max_step),
        };
        s.check()?;
        Ok(Interface::ModelExchange(s))
    }

    /// The options as written (the inverse of [`Interface::parse`], defaults left out).
    pub fn text(&self) -> InterfaceText {
        match self {
            Interface::Default => InterfaceText::default(),
            Interface::CoSimulation => InterfaceText { interface: Some("co-simulation".into()), ..Default::default() },
            Interface::ModelExchange(s) => {
                let d = SolverOptions::default();
                InterfaceText {
                    interface: Some("model-exchange".into()),
                    solver: (s.method != d.method).then(|| s.method.name().to_string()),
                    rtol: (s.rtol != d.rtol).then_some(s.rtol),
                    atol: (s.atol != d.atol).then_some(s.atol),
                    max_step: s.max_step,
                }
            }
        }
    }
}

/// The opened FMU that [`instantiate`] makes the instances of `path` for `interface` from (the
/// same [`Fmu::open_as`] cache entry): a caller that keeps it keeps the FMU unpacked and loaded
/// for the next [`instantiate`] of the file.
pub fn open(path: &std::path::Path, interface: &Interface) -> Result<std::sync::Arc<Fmu>, FmuError> {
    use torsion_fmi_schema::InterfaceKind;
    match interface {
        Interface::CoSimulation => Fmu::open(path),
        Interface::Default => match Fmu::open(path) {
            Err(FmuError::ModelExchangeOnly { .. }) => Fmu::open_as(path, InterfaceKind::ModelExchange),
            r => r,
        },
        Interface::ModelExchange(_) => Fmu::open_as(path, InterfaceKind::ModelExchange),
    }
}

/// Open the FMU file `path` for `interface` and make instance `name` of it: the one entry of
/// scripts and system descriptions. [`Interface::Default`] takes Co-Simulation when the FMU
/// has it, else Model Exchange.
pub fn instantiate(
    path: &std::path::Path,
    name: &str,
    interface: &Interface,
) -> Result<torsion_core::Instance, FmuError> {
    use torsion_fmi_schema::InterfaceKind;
    let solver = match interface {
        Interface::CoSimulation => return Fmu::open(path)?.instantiate(name),
        Interface::Default => match Fmu::open(path) {
            Ok(f) => return f.instantiate(name),
            Err(FmuError::ModelExchangeOnly { .. }) => SolverOptions::default(),
            Err(e) => return Err(e),
        },
        Interface::ModelExchange(s) => *s,
    };
    let fmu = Fmu::open_as(path, InterfaceKind::ModelExchange)?;
    let b = fmu.me_block(name, &InstanceOptions::default(), &solver)?;
    Ok(torsion_core::Instance::new(name, Box::new(b)))
}
