//! [`Instance`]: a named block with its value vector and an FMI-style lifecycle.
//!
//! The instance is the checked, FMI-shaped face of a block: get/set by value
//! reference with causality, type, range and phase checks, lazy evaluation of
//! direct-feedthrough outputs, and state snapshots. The FMI export layer sits on
//! top of it; the master uses its unchecked fast path ([`Instance::parts`],
//! [`Instance::do_step_unchecked`], the two-phase [`Instance::post_step_unchecked`] and
//! [`Instance::finish_step_unchecked`]) in the step loop after checking everything
//! once when the system is built.
//!
//! ```text
//!   new ──► Instantiated ──enter_initialization(t0)──► Initialization
//!              ▲   set params/inputs                     set params/inputs, get (lazy configure)
//!              │                                         │ exit_initialization
//!            reset ◄──────────────── any ◄────────────── ▼
//!                                                    Stepping ── do_step(t,h), set inputs/tunables, get
//!                                                        │ terminate         │ error in do_step
//!                                                        ▼                   ▼
//!                                                    Terminated            Failed (get, reset only)
//! ```

use crate::block::Block;
use crate::error::{BlockError, Error, Phase};
use crate::spec::BlockSpec;
use crate::var::{Causality, Initial, ValueRef, VarSpec, VarType, Variability};
use serde::{Deserialize, Serialize};

/// A named block instance with its values and lifecycle phase.
pub struct Instance {
    name: String,
    block: Box<dyn Block>,
    values: Vec<f64>,
    phase: Phase,
    t0: f64,
    time: f64,
    /// `configure` + `initialize` reflect the current parameters.
    configured: bool,
    /// Inputs changed since the last `evaluate`.
    stale: bool,
    /// `stale` only because of the last `do_step` (no value set since): the outputs are
    /// evaluated lazily, at the time that step ended.
    stepped: bool,
    /// The outputs and locals, which must stay finite, as runs of consecutive value
    /// references `start..end` (the table of a block does not change).
    checked: Box<[(u32, u32)]>,
    /// Per value reference, what the get and set fast paths need from its row.
    slots: Box<[Slot]>,
}

/// What a get or set of one value reference needs to know, copied from its [`VarSpec`] row
/// once ([`Instance::new`]): no row lookup through the block per call.
#[derive(Debug, Clone, Copy)]
struct Slot {
    ty: VarType,
    /// A read needs the outputs evaluated first (a feedthrough output or a local, which
    /// `evaluate` may write; a state-only output is written by `do_step`).
    evaluated: bool,
    /// An input: settable in every phase before `Terminated` and `Failed`, no reconfigure.
    input: bool,
    /// Not an input: a set is initialization data (a parameter, a start value).
    param: bool,
    min: f64,
    max: f64,
    min_open: bool,
    max_open: bool,
}

impl Slot {
    fn of(v: &VarSpec) -> Slot {
        Slot {
            ty: v.ty,
            evaluated: match v.causality {
                Causality::Output => !v.depends_on.is_empty(),
                Causality::Local => true,
                Causality::Parameter | Causality::Input => false,
            },
            input: v.causality == Causality::Input,
            param: v.causality != Causality::Input,
            min: v.min,
            max: v.max,
            min_open: v.min_open,
            max_open: v.max_open,
        }
    }

    /// [`VarSpec::admits`] of the row.
    #[inline]
    fn admits(&self, x: f64) -> bool {
        let lo = if self.min_open { x > self.min } else { x >= self.min };
        let hi = if self.max_open { x < self.max } else { x <= self.max };
        let whole = match self.ty {
            VarType::Real => true,
            VarType::Integer => x.fract() == 0.0,
            VarType::Boolean => x == 0.0 || x == 1.0,
        };
        lo && hi && whole && x.is_finite()
    }
}

/// An owned copy of everything an instance needs to continue from a point:
/// values, the block's internal state, phase and time (FMI `GetFMUstate`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Block kind of the instance it was taken from.
    pub kind: String,
    /// The value vector, indexed by value reference.
    pub values: Vec<f64>,
    /// The block's internal state ([`Block::state`]).
    pub internal: Vec<f64>,
    /// Lifecycle phase.
    pub phase: Phase,
    /// Start time of the experiment (s).
    pub t0: f64,
    /// Current communication point (s).
    pub time: f64,
    /// Whether the block was configured and initialized with the current parameters.
    pub configured: bool,
}

impl Instance {
    /// Instantiate: the value vector takes the start values of the spec.
    pub fn new(name: impl Into<String>, block: Box<dyn Block>) -> Self {
        let values = block.spec().start_values();
        let mut checked: Vec<(u32, u32)> = Vec::new();
        for (i, v) in block.spec().vars.iter().enumerate() {
            if matches!(v.causality, Causality::Output | Causality::Local) {
                match checked.last_mut() {
                    Some(r) if r.1 == i as u32 => r.1 += 1,
                    _ => checked.push((i as u32, i as u32 + 1)),
                }
            }
        }
        let slots = block.spec().vars.iter().map(Slot::of).collect();
        Instance {
            name: name.into(),
            block,
            values,
            phase: Phase::Instantiated,
            t0: 0.0,
            time: 0.0,
            configured: false,
            stale: true,
            stepped: false,
            checked: checked.into(),
            slots,
        }
    }

    /// Instance name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The block's variable table.
    pub fn spec(&self) -> &BlockSpec {
        self.block.spec()
    }
    /// Block kind.
    pub fn kind(&self) -> &str {
        &self.block.spec().kind
    }
    /// Lifecycle phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }
    /// Current communication point (time of the last completed step).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Sample time of a sampled block (after initialization).
    pub fn sample_time(&self) -> Option<f64> {
        self.block.sample_time()
    }
    /// [`Block::tolerates_stale_input`] of the block.
    pub fn tolerates_stale_input(&self) -> bool {
        self.block.tolerates_stale_input()
    }
    /// Raw values by value reference, as last computed (no lazy evaluation).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Unchecked fast path for masters: the block and its value vector.
    /// The caller is responsible for the lifecycle and for value checks; it
    /// advances time with [`Instance::do_step_unchecked`], not through the block.
    pub fn parts(&mut self) -> (&mut dyn Block, &mut [f64]) {
        (self.block.as_mut(), &mut self.values)
    }

    /// Fast path of the feedthrough evaluation for masters: the block's
    /// `evaluate(t)` on the value vector, without the phase and finite checks
    /// (the master checks each value it transfers). If the block fails, its
    /// phase is [`Phase::Failed`] and the error is [`Error::Block`] with the
    /// instance, its kind and `t`.
    #[inline]
    pub fn evaluate_unchecked(&mut self, t: f64) -> Result<(), Error> {
        match self.block.evaluate(t, &mut self.values) {
            Ok(()) => Ok(()),
            Err(e) => Err(self.failed_step(t, t, e)),
        }
    }

    /// Fast path of [`Instance::do_step`] for masters: the block's `do_step(t, h)`
    /// on the value vector, without the checks (phase, `t`, `h`, finite values)
    /// and without the lazy evaluation before and after it (a master copies
    /// inputs and evaluates feedthrough outputs in its own order). Time and
    /// phase follow [`Instance::do_step`]: afterwards the instance is at the
    /// communication point `t_end` (`t + h` on the master's time grid, given so
    /// that it is the grid's value and not a rounded sum); if the block fails,
    /// it stays at `t`, its phase is [`Phase::Failed`], and the error is
    /// [`Error::Block`] with the instance, its kind and `t`. A block that ends the
    /// simulation ([`BlockError::Terminated`]) is at `t_end` in phase [`Phase::Terminated`],
    /// and the error is [`Error::Block`] with `t_end`.
    #[inline]
    pub fn do_step_unchecked(&mut self, t: f64, h: f64, t_end: f64) -> Result<(), Error> {
        match self.block.do_step(t, h, &mut self.values) {
            Ok(()) => {
                self.time = t_end;
                Ok(())
            }
            Err(e) => Err(self.failed_step(t, t_end, e)),
        }
    }

    /// The first half of a two-phase [`Instance::do_step_unchecked`] ([`Block::post_step`]):
    /// `Ok(false)` when the step is complete (then as `do_step_unchecked`), `Ok(true)` when
    /// it was only posted: the instance stays at `t` until [`Instance::finish_step_unchecked`],
    /// which must come next for this instance. Errors as of `do_step_unchecked`.
    #[inline]
    pub fn post_step_unchecked(&mut self, t: f64, h: f64, t_end: f64) -> Result<bool, Error> {
        match self.block.post_step(t, h, &mut self.values) {
            Ok(posted) => {
                if !posted {
                    self.time = t_end;
                }
                Ok(posted)
            }
            Err(e) => Err(self.failed_step(t, t_end, e)),
        }
    }

    /// Complete a step from `t` posted by [`Instance::post_step_unchecked`]; time, phase
    /// and errors then as after [`Instance::do_step_unchecked`]`(t, _, t_end)`.
    #[inline]
    pub fn finish_step_unchecked(&mut self, t: f64, t_end: f64) -> Result<(), Error> {
        match self.block.finish_step(&mut self.values) {
            Ok(()) => {
                self.time = t_end;
                Ok(())
            }
            Err(e) => Err(self.failed_step(t, t_end, e)),
        }
    }

    /// A failed `do_step` from `t`; a [`BlockError::Terminated`] is a completed step to
    /// `t_end` after which the instance is in phase [`Phase::Terminated`].
    #[cold]
    #[inline(never)]
    fn failed_step(&mut self, t: f64, t_end: f64, e: BlockError) -> Error {
        if matches!(e, BlockError::Terminated { .. }) {
            self.time = t_end;
            self.phase = Phase::Terminated;
        } else {
            self.time = t;
            self.phase = Phase::Failed;
        }
        self.block_err(e)
    }

    /// Value reference of `name`, or an error listing the known names.
    pub fn vr(&self, name: &str) -> Result<ValueRef, Error> {
        self.spec().vr(name).ok_or_else(|| match self.spec().array_range(name) {
            Some((array, range)) => Error::NoElement {
                instance: self.name.clone(),
                kind: self.kind().to_string(),
                name: name.to_string(),
                range: format!("'{array}' has {range}"),
            },
            None => Error::UnknownVariable {
                instance: self.name.clone(),
                kind: self.kind().to_string(),
                name: name.to_string(),
                known: self.spec().names(),
            },
        })
    }

    #[cold]
    #[inline(never)]
    fn unknown_vr(&self, vr: ValueRef) -> Error {
        Error::UnknownValueRef {
            instance: self.name.clone(),
            kind: self.kind().to_string(),
            vr,
            count: self.spec().vars.len(),
        }
    }

    fn block_err(&self, source: BlockError) -> Error {
        Error::Block { instance: self.name.clone(), kind: self.kind().to_string(), time: self.time, source }
    }

    fn illegal(&self, call: &'static str) -> Error {
        Error::IllegalCall { instance: self.name.clone(), kind: self.kind().to_string(), call, phase: self.phase }
    }

    /// Check that `value` may be written to `vr` now; returns whether it is a
    /// tunable parameter changed while stepping (which needs a reconfigure).
    #[inline]
    fn check_set(&self, var: &VarSpec, value: f64, ty: VarType) -> Result<bool, Error> {
        let forbid = |why: String| Error::Forbidden {
            instance: self.name.clone(),
            kind: self.kind().to_string(),
            action: "set",
            var: var.name.to_string(),
            phase: self.phase,
            why,
        };
        if var.ty != ty {
            return Err(forbid(format!("it is of type {:?}, not {:?}", var.ty, ty)));
        }
        let early = matches!(self.phase, Phase::Instantiated | Phase::Initialization);
        let retune = match (var.causality, var.variability) {
            (Causality::Parameter, Variability::Tunable) if self.phase == Phase::Stepping => true,
            (Causality::Parameter, _) if early => false,
            (Causality::Parameter, _) => {
                return Err(forbid("a fixed parameter can only be set before initialization ends".into()))
            }
            (Causality::Input, _) if early || self.phase == Phase::Stepping => false,
            (Causality::Input, _) => return Err(forbid("inputs can be set only before or while stepping".into())),
            // FMI: the start value of an output or local with initial="exact" may be set before
            // and during initialization, with initial="approx" before it only.
            (Causality::Output | Causality::Local, _)
                if (var.initial == Initial::Exact && early)
                    || (var.initial == Initial::Approx && self.phase == Phase::Instantiated) =>
            {
                false
            }
            (Causality::Output | Causality::Local, _) if var.initial != Initial::Calculated => {
                let when = if var.initial == Initial::Exact {
                    "before initialization ends"
                } else {
                    "before initialization (initial=\"approx\")"
                };
                return Err(forbid(format!(
                    "it has causality {:?}; its start value can be set only {when}",
                    var.causality
                )));
            }
            (Causality::Output | Causality::Local, _) => {
                return Err(forbid(format!("it has causality {:?}", var.causality)))
            }
        };
        if !var.admits(value) {
            return Err(Error::OutOfRange {
                instance: self.name.clone(),
                kind: self.kind().to_string(),
                var: var.name.to_string(),
                value,
                allowed: var.range_text(),
            });
        }
        Ok(retune)
    }

    /// Set `vrs` to the values `val(0)`, …, `val(n - 1)` of type `ty`, every value checked
    /// ([`Instance::check_set`]) before any is written. Inputs in range in a phase that
    /// takes inputs (the step loop of an importer) are checked from their [`Slot`]s alone.
    #[inline]
    fn set_values(&mut self, vrs: &[ValueRef], n: usize, val: impl Fn(usize) -> f64, ty: VarType) -> Result<(), Error> {
        if vrs.len() != n {
            return Err(Error::LengthMismatch { instance: self.name.clone(), refs: vrs.len(), values: n });
        }
        let takes_inputs = matches!(self.phase, Phase::Instantiated | Phase::Initialization | Phase::Stepping);
        let inputs = takes_inputs
            && vrs
                .iter()
                .enumerate()
                .all(|(k, &vr)| self.slots.get(vr as usize).is_some_and(|s| s.input && s.ty == ty && s.admits(val(k))));
        if !inputs {
            let vals: Vec<f64> = (0..n).map(val).collect();
            return self.set_checked(vrs, &vals, ty);
        }
        for (k, &vr) in vrs.iter().enumerate() {
            self.values[vr as usize] = val(k);
        }
        self.stale = true;
        self.stepped = false;
        Ok(())
    }

    /// [`Instance::set_values`] of anything: parameters (a retune), start values, and the errors.
    #[cold]
    #[inline(never)]
    fn set_checked(&mut self, vrs: &[ValueRef], vals: &[f64], ty: VarType) -> Result<(), Error> {
        let mut retune = false;
        let spec = self.block.spec();
        for (&vr, &x) in vrs.iter().zip(vals) {
            let Some(var) = spec.vars.get(vr as usize) else { return Err(self.unknown_vr(vr)) };
            retune |= self.check_set(var, x, ty)?;
        }
        // Only a retune can be refused after the values are written: keep the old ones for it.
        let old: Vec<f64> = if retune { vrs.iter().map(|&vr| self.values[vr as usize]).collect() } else { Vec::new() };
        let mut params = false;
        for (&vr, &x) in vrs.iter().zip(vals) {
            self.values[vr as usize] = x;
            // A start value of an output or local is initialization data, like a parameter.
            params |= self.slots[vr as usize].param;
        }
        self.stale = true;
        self.stepped = false;
        if params && !retune {
            self.configured = false;
        }
        if retune {
            if let Err(e) = self.block.configure(&self.values) {
                for (&vr, &x) in vrs.iter().zip(&old) {
                    self.values[vr as usize] = x;
                }
                return Err(self.block_err(e));
            }
        }
        Ok(())
    }

    /// Set real variables by value reference.
    pub fn set_real(&mut self, vrs: &[ValueRef], vals: &[f64]) -> Result<(), Error> {
        self.set_values(vrs, vals.len(), |k| vals[k], VarType::Real)
    }
    /// Set integer variables by value reference.
    pub fn set_integer(&mut self, vrs: &[ValueRef], vals: &[i32]) -> Result<(), Error> {
        self.set_values(vrs, vals.len(), |k| vals[k] as f64, VarType::Integer)
    }
    /// Set boolean variables by value reference.
    pub fn set_boolean(&mut self, vrs: &[ValueRef], vals: &[bool]) -> Result<(), Error> {
        self.set_values(vrs, vals.len(), |k| if vals[k] { 1.0 } else { 0.0 }, VarType::Boolean)
    }
    /// Set one variable by name, whatever its type (integers must be whole, booleans 0/1).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), Error> {
        let vr = self.vr(name)?;
        let ty = self.slots[vr as usize].ty;
        self.set_values(&[vr], 1, |_| value, ty)
    }

    /// Make outputs consistent with the current parameters and inputs; a
    /// non-finite result is an error (and phase `Failed`), never a value handed out.
    fn refresh(&mut self) -> Result<(), Error> {
        if self.phase == Phase::Initialization && !self.configured {
            self.configure_and_initialize()?;
        }
        if self.stale && matches!(self.phase, Phase::Initialization | Phase::Stepping) {
            if let Err(e) = self.block.evaluate(self.time, &mut self.values) {
                let t = self.time;
                return Err(self.failed_step(t, t, e));
            }
            self.stale = false;
            self.stepped = false;
            self.check_finite()?;
        }
        Ok(())
    }

    fn configure_and_initialize(&mut self) -> Result<(), Error> {
        for (i, var) in self.spec().vars.iter().enumerate() {
            let x = self.values[i];
            if matches!(var.causality, Causality::Parameter | Causality::Input) && !var.admits(x) {
                return Err(Error::OutOfRange {
                    instance: self.name.clone(),
                    kind: self.kind().to_string(),
                    var: var.name.to_string(),
                    value: x,
                    allowed: var.range_text(),
                });
            }
        }
        self.block.configure(&self.values).map_err(|e| self.block_err(e))?;
        self.block.initialize(self.t0, &mut self.values).map_err(|e| self.block_err(e))?;
        self.configured = true;
        self.stale = true;
        self.stepped = false;
        Ok(())
    }

    /// Check that `vrs` (for `n` values) are variables of type `ty`, and make what they read
    /// current: evaluate the outputs if a read needs them (a feedthrough output or a local
    /// after a set; anything after a retune) — the lazy evaluation of the module doc.
    #[inline]
    fn prepare_get(&mut self, vrs: &[ValueRef], n: usize, ty: VarType) -> Result<(), Error> {
        if vrs.len() != n {
            return Err(Error::LengthMismatch { instance: self.name.clone(), refs: vrs.len(), values: n });
        }
        let mut evaluate = false;
        for &vr in vrs {
            match self.slots.get(vr as usize) {
                Some(s) if s.ty == ty => evaluate |= s.evaluated,
                _ => return Err(self.get_refused(vr, ty)),
            }
        }
        // A state-only output needs no evaluation after a step, but does after a retune
        // (a source's output follows its parameters): evaluate on either.
        if evaluate || !self.stepped {
            self.refresh()
        } else if self.phase == Phase::Initialization && !self.configured {
            self.configure_and_initialize()
        } else {
            Ok(())
        }
    }

    /// The error of a get of `vr` as type `ty` that [`Instance::prepare_get`] refuses.
    #[cold]
    #[inline(never)]
    fn get_refused(&self, vr: ValueRef, ty: VarType) -> Error {
        let Some(var) = self.spec().vars.get(vr as usize) else { return self.unknown_vr(vr) };
        Error::Forbidden {
            instance: self.name.clone(),
            kind: self.kind().to_string(),
            action: "get",
            var: var.name.to_string(),
            phase: self.phase,
            why: format!("it is of type {:?}, not {:?}", var.ty, ty),
        }
    }

    /// Get real variables by value reference (evaluates feedthrough outputs if inputs changed).
    pub fn get_real(&mut self, vrs: &[ValueRef], out: &mut [f64]) -> Result<(), Error> {
        self.prepare_get(vrs, out.len(), VarType::Real)?;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = self.values[vr as usize];
        }
        Ok(())
    }
    /// Get integer variables by value reference (evaluates feedthrough outputs if inputs changed).
    /// A value outside the `i32` range is an error naming the variable, never a saturated value.
    pub fn get_integer(&mut self, vrs: &[ValueRef], out: &mut [i32]) -> Result<(), Error> {
        self.prepare_get(vrs, out.len(), VarType::Integer)?;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            let x = self.values[vr as usize];
            if !(x >= i32::MIN as f64 && x <= i32::MAX as f64) {
                return Err(self.not_i32(vr, x));
            }
            *o = x as i32;
        }
        Ok(())
    }

    #[cold]
    #[inline(never)]
    fn not_i32(&self, vr: ValueRef, x: f64) -> Error {
        Error::Forbidden {
            instance: self.name.clone(),
            kind: self.kind().to_string(),
            action: "get",
            var: self.spec().vars[vr as usize].name.to_string(),
            phase: self.phase,
            why: format!("its value {} does not fit a 32-bit integer", crate::Num(x)),
        }
    }

    /// Get boolean variables by value reference (evaluates feedthrough outputs if inputs changed).
    pub fn get_boolean(&mut self, vrs: &[ValueRef], out: &mut [bool]) -> Result<(), Error> {
        self.prepare_get(vrs, out.len(), VarType::Boolean)?;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = self.values[vr as usize] != 0.0;
        }
        Ok(())
    }
    /// Get one variable by name, whatever its type.
    pub fn get(&mut self, name: &str) -> Result<f64, Error> {
        let vr = self.vr(name)?;
        self.refresh()?;
        Ok(self.values[vr as usize])
    }

    /// FMI `SetupExperiment` + `EnterInitializationMode`: start time `t0`.
    pub fn enter_initialization(&mut self, t0: f64) -> Result<(), Error> {
        if self.phase != Phase::Instantiated {
            return Err(self.illegal("enter_initialization"));
        }
        if !t0.is_finite() {
            return Err(self.block_err(BlockError::out_of_range("t0", t0, "finite real")));
        }
        self.t0 = t0;
        self.time = t0;
        self.configured = false;
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// FMI `ExitInitializationMode`: validates parameters, initializes, evaluates outputs.
    pub fn exit_initialization(&mut self) -> Result<(), Error> {
        if self.phase != Phase::Initialization {
            return Err(self.illegal("exit_initialization"));
        }
        self.refresh()?;
        self.phase = Phase::Stepping;
        self.check_finite()
    }

    /// Shorthand: enter and exit initialization at `t0`.
    pub fn initialize(&mut self, t0: f64) -> Result<(), Error> {
        self.enter_initialization(t0)?;
        self.exit_initialization()
    }

    /// Advance from the communication point `t` by `h` (FMI `DoStep`).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        if self.phase != Phase::Stepping {
            return Err(self.illegal("do_step"));
        }
        if !(h > 0.0 && h.is_finite()) {
            return Err(self.block_err(BlockError::out_of_range("step size h", h, "finite real in (0, inf)")));
        }
        if !t.is_finite() {
            return Err(self.block_err(BlockError::out_of_range("communication point t", t, "finite real")));
        }
        if self.stale {
            // Nothing set since the last step: its outputs are evaluated at its end time; else
            // with the inputs set since, at `t`.
            if !self.stepped {
                self.time = t;
            }
            self.refresh()?;
        }
        self.time = t;
        if let Err(e) = self.block.do_step(t, h, &mut self.values) {
            return Err(self.failed_step(t, t + h, e));
        }
        self.time = t + h;
        // The feedthrough outputs at `t + h` are evaluated by the next read or step, with
        // the inputs then (evaluate is idempotent); what the step wrote is checked now.
        self.stale = true;
        self.stepped = true;
        self.check_finite()
    }

    /// Step from the current time by `h`.
    pub fn step(&mut self, h: f64) -> Result<(), Error> {
        self.do_step(self.time, h)
    }

    /// Put the instance in phase `Failed` (a master found one of its values
    /// non-finite); only `get` and `reset` are allowed afterwards.
    pub fn fail(&mut self) {
        self.phase = Phase::Failed;
    }

    /// Error (and phase `Failed`) if an output or local is NaN or infinite.
    #[inline]
    pub fn check_finite(&mut self) -> Result<(), Error> {
        // `x · 0` is NaN exactly for a NaN or an infinite `x`: one branch for all values.
        let mut acc = 0.0;
        for &(a, b) in self.checked.iter() {
            for &x in &self.values[a as usize..b as usize] {
                acc += x * 0.0;
            }
        }
        if acc == 0.0 {
            return Ok(());
        }
        self.non_finite()
    }

    #[cold]
    #[inline(never)]
    fn non_finite(&mut self) -> Result<(), Error> {
        if let Some(i) = first_non_finite(self.spec(), &self.values) {
            self.phase = Phase::Failed;
            let var = self.spec().vars[i].name.to_string();
            return Err(self.block_err(BlockError::NonFinite { var, value: self.values[i] }));
        }
        Ok(())
    }

    /// FMI `Terminate`.
    pub fn terminate(&mut self) -> Result<(), Error> {
        if !matches!(self.phase, Phase::Stepping | Phase::Initialization) {
            return Err(self.illegal("terminate"));
        }
        // The outputs stay readable after terminate: evaluate what the last step left lazy.
        if self.phase == Phase::Stepping {
            self.refresh()?;
        }
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// FMI `Reset`: back to the freshly instantiated state with start values.
    pub fn reset(&mut self) {
        self.values = self.spec().start_values();
        self.phase = Phase::Instantiated;
        self.t0 = 0.0;
        self.time = 0.0;
        self.configured = false;
        self.stale = true;
        self.stepped = false;
    }

    /// An owned snapshot of the complete instance state; fails when the block
    /// cannot hand out its internal state (an imported FMU's failed state call).
    pub fn snapshot(&mut self) -> Result<Snapshot, Error> {
        let mut internal = Vec::new();
        self.block.state(&mut internal).map_err(|e| self.block_err(e))?;
        Ok(Snapshot {
            kind: self.kind().to_string(),
            values: self.values.clone(),
            internal,
            phase: self.phase,
            t0: self.t0,
            time: self.time,
            configured: self.configured,
        })
    }

    /// Restore a snapshot taken from an instance of the same kind.
    pub fn restore(&mut self, s: &Snapshot) -> Result<(), Error> {
        if s.kind != self.kind() || s.values.len() != self.values.len() {
            return Err(self.block_err(BlockError::Other(format!(
                "snapshot of kind {} with {} values does not fit this instance ({} values)",
                s.kind,
                s.values.len(),
                self.values.len()
            ))));
        }
        if s.configured {
            // Derived data (e.g. discretized matrices) depends on parameters only.
            self.block.configure(&s.values).map_err(|e| self.block_err(e))?;
        }
        self.block.set_state(&s.internal).map_err(|e| self.block_err(e))?;
        self.values.clone_from(&s.values);
        self.phase = s.phase;
        self.t0 = s.t0;
        self.time = s.time;
        self.configured = s.configured;
        self.stale = true;
        self.stepped = false;
        Ok(())
    }
}

/// Index of the first output or local that is not finite.
pub fn first_non_finite(spec: &BlockSpec, values: &[f64]) -> Option<usize> {
    spec.vars
        .iter()
        .zip(values)
        .position(|(v, x)| matches!(v.causality, Causality::Output | Causality::Local) && !x.is_finite())
}
