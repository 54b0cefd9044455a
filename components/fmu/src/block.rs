//! [`FmuBlock`]: one FMU instance behind torsion's [`Block`] trait.
//!
//! | `Block` call          | FMU calls |
//! |-----------------------|-----------|
//! | construction          | instantiate (Co-Simulation; FMI 3: no event mode, no early return) |
//! | `configure` (stepping)| set the inputs if any changed, then every tunable parameter (the next `evaluate` then gets every output and local) |
//! | `initialize(t0)`      | (reset, if initialized before) · FMI 2 `SetupExperiment(t0)` · set parameters and inputs · enter / exit initialization (FMI 3: with `t0`) · get outputs and locals |
//! | `evaluate(t)`         | set the inputs if any changed · get the feedthrough outputs and the locals (after a retune: all outputs) |
//! | `do_step(t, h)`       | set the inputs if any changed · `DoStep(t, h)` · get the state-only outputs and the locals (the FMU asks to end the simulation: every output and local, then [`BlockError::Terminated`]) |
//! | `state` / `set_state` | get / set (serialized when possible) FMU state |
//! | drop                  | terminate (if initialized) · free instance |
//!
//! A failed FMU call is an error of the `Block` call that made it (`evaluate` too),
//! naming the FMU, the function, the status, the time and the FMU's last log message;
//! after it the instance refuses to step until it is initialized again or a state is restored.
#![forbid(unsafe_code)]

use crate::abi::{Failure, RawInstance};
use crate::fmu::Fmu;
use crate::model::ValueKind;
use std::sync::Arc;
use torsion_core::log::{Level, LogRecord};
use torsion_core::{check_sample_step, Block, BlockError, BlockSpec, Causality, Variability};

/// Variables of one C type exchanged in one call.
#[derive(Debug, Clone, Default)]
struct Group {
    kind: Option<ValueKind>,
    fmi: Vec<u32>,
    idx: Vec<usize>,
}

/// Split rows `rows` of the table into groups by C type. A row of an FMI 3 array brings the
/// whole array (FMI 3 gets and sets whole arrays): its value reference once, all its rows.
fn groups(fmu: &Fmu, rows: impl Iterator<Item = usize>) -> Vec<Group> {
    let mut out: Vec<Group> = Vec::new();
    let mut arrays = std::collections::HashSet::new();
    for i in rows {
        let m = fmu.var_map()[i];
        let first = i - m.element as usize;
        if m.elements > 1 && !arrays.insert(first) {
            continue;
        }
        let rows = first..first + m.elements as usize;
        match out.iter_mut().find(|g| g.kind == Some(m.kind)) {
            Some(g) => {
                g.fmi.push(m.fmi_vr);
                g.idx.extend(rows);
            }
            None => out.push(Group { kind: Some(m.kind), fmi: vec![m.fmi_vr], idx: rows.collect() }),
        }
    }
    out
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Stepping,
    /// The FMU asked to end the simulation in `do_step`: values can be read, nothing else.
    Ended,
    Failed,
}

/// One FMU instance as a torsion [`Block`] (see the module doc). `Send`, not
/// `Sync`: an instance may move between threads but is used by one at a time.
pub struct FmuBlock {
    fmu: Arc<Fmu>,
    name: String,
    raw: RawInstance,
    phase: Phase,
    inputs: Vec<Group>,
    /// Inputs as last sent, bit patterns, per row (NaN bits = never sent).
    sent: Vec<u64>,
    input_rows: Vec<usize>,
    /// The tunable parameters, all sent by `configure`.
    tunables: Vec<Group>,
    settable: Vec<usize>,
    /// Outputs and locals whose start value may be set before initialization (FMI
    /// `initial="exact"` or `"approx"`): sent by `initialize` when changed from the description's.
    start_rows: Vec<usize>,
    /// Read by `evaluate`: the feedthrough outputs and the locals that are not fixed.
    eval_out: Vec<Group>,
    step_out: Vec<Group>,
    all_out: Vec<Group>,
    scratch: Vec<f64>,
    /// Step size of the first step, for an FMU that cannot change it.
    first_h: Option<f64>,
    /// Tunable parameters were sent or a state restored since the last read: the next
    /// `evaluate` reads every output and local (any may depend on a parameter, e.g. a source's `y`).
    read_all: bool,
}

/// The parts of an [`FmuBlock`] an input transfer works on (borrowed apart from the lock).
struct Io<'a> {
    raw: &'a mut RawInstance,
    inputs: &'a [Group],
    rows: &'a [usize],
    sent: &'a mut [u64],
    scratch: &'a mut [f64],
}

fn guard(l: &Option<std::sync::Mutex<()>>) -> Option<std::sync::MutexGuard<'_, ()>> {
    l.as_ref().map(|l| l.lock().unwrap_or_else(|p| p.into_inner()))
}

const NEVER: u64 = 0x7ff8_dead_beef_0001;

impl FmuBlock {
    pub(crate) fn new(fmu: Arc<Fmu>, name: String, raw: RawInstance) -> Self {
        let spec = fmu.spec();
        let rows = |c: Causality| (0..spec.vars.len()).filter(move |&i| spec.vars[i].causality == c);
        let input_rows: Vec<usize> = rows(Causality::Input).collect();
        let ft: Vec<usize> = rows(Causality::Output).filter(|&i| !spec.vars[i].depends_on.is_empty()).collect();
        let state_only = rows(Causality::Output).filter(|&i| spec.vars[i].depends_on.is_empty());
        let locals = rows(Causality::Local).filter(|&i| spec.vars[i].variability != Variability::Fixed);
        let locals: Vec<usize> = locals.collect();
        let step_rows: Vec<usize> = state_only.chain(locals.iter().copied()).collect();
        // A model description gives no dependencies for locals: they may depend on the inputs.
        let eval_rows: Vec<usize> = ft.into_iter().chain(locals).collect();
        let all_rows = rows(Causality::Output).chain(rows(Causality::Local));
        let tunables: Vec<usize> =
            rows(Causality::Parameter).filter(|&i| spec.vars[i].variability == Variability::Tunable).collect();
        let settable = (0..spec.vars.len())
            .filter(|&i| matches!(spec.vars[i].causality, Causality::Parameter | Causality::Input))
            .collect();
        let start_rows = (0..spec.vars.len())
            .filter(|&i| {
                matches!(spec.vars[i].causality, Causality::Output | Causality::Local)
                    && spec.vars[i].initial != torsion_core::Initial::Calculated
            })
            .collect();
        FmuBlock {
            start_rows,
            inputs: groups(&fmu, input_rows.iter().copied()),
            eval_out: groups(&fmu, eval_rows.into_iter()),
            step_out: groups(&fmu, step_rows.into_iter()),
            all_out: groups(&fmu, all_rows),
            sent: vec![NEVER; spec.vars.len()],
            scratch: vec![0.0; spec.vars.len()],
            input_rows,
            tunables: groups(&fmu, tunables.into_iter()),
            settable,
            name,
            raw,
            phase: Phase::Instantiated,
            first_h: None,
            read_all: false,
            fmu,
        }
    }

    /// The FMU this instance belongs to.
    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }

    /// The last message the FMU logged for this instance (`(none)` if none).
    pub fn last_log(&self) -> String {
        self.raw.log().last_message()
    }

    fn fail(&self, f: Failure, t: f64) -> BlockError {
        BlockError::Other(format!(
            "FMU {}: {} {} at t = {t} s; last log message: {}",
            self.fmu.model_name(),
            f.function,
            crate::exact::name_refs(self.fmu.description(), &f.outcome),
            self.last_log()
        ))
    }

    /// Send `rows` (grouped) from `v`.
    fn send(raw: &mut RawInstance, gs: &[Group], v: &[f64], scratch: &mut [f64]) -> Result<(), Failure> {
        for g in gs {
            let s = &mut scratch[..g.idx.len()];
            for (x, &i) in s.iter_mut().zip(&g.idx) {
                *x = v[i];
            }
            raw.set(g.kind.unwrap_or(ValueKind::F64), &g.fmi, s)?;
        }
        Ok(())
    }

    fn fetch(raw: &mut RawInstance, gs: &[Group], v: &mut [f64], scratch: &mut [f64]) -> Result<(), Failure> {
        for g in gs {
            let s = &mut scratch[..g.idx.len()];
            raw.get(g.kind.unwrap_or(ValueKind::F64), &g.fmi, s)?;
            for (&x, &i) in s.iter().zip(&g.idx) {
                v[i] = x;
            }
        }
        Ok(())
    }

    /// Send the inputs if any differs (bitwise) from what was sent last.
    fn push_inputs(io: Io, v: &[f64]) -> Result<(), Failure> {
        if io.rows.iter().all(|&i| io.sent[i] == v[i].to_bits()) {
            return Ok(());
        }
        Self::send(io.raw, io.inputs, v, io.scratch)?;
        for &i in io.rows {
            io.sent[i] = v[i].to_bits();
        }
        Ok(())
    }
}

impl Block for FmuBlock {
    fn spec(&self) -> &BlockSpec {
        self.fmu.spec()
    }

    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        if self.phase != Phase::Stepping {
            // Before initialization the values are sent by `initialize`.
            return Ok(());
        }
        // Every tunable, changed or not: the native instance calls `configure` on any set of
        // one (a controller's bumpless retune then re-derives its state), so the FMU gets a set.
        if self.tunables.is_empty() {
            return Ok(());
        }
        let g = guard(&self.fmu.call_lock);
        let raw = &mut self.raw;
        // Inputs set before the parameter change reach the FMU first, in the order the
        // native instance sees them (a block may use its inputs when a gain changes).
        let io =
            Io { raw, inputs: &self.inputs, rows: &self.input_rows, sent: &mut self.sent, scratch: &mut self.scratch };
        let r = Self::push_inputs(io, v).and_then(|()| Self::send(raw, &self.tunables, v, &mut self.scratch));
        drop(g);
        if let Err(f) = r {
            // An Error status leaves the FMU able to do only reset, restore a state, or free.
            self.phase = Phase::Failed;
            return Err(self.fail(f, f64::NAN));
        }
        self.read_all = true;
        Ok(())
    }

    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let _g = guard(&self.fmu.call_lock);
        let raw = &mut self.raw;
        let r = (|| {
            if self.phase != Phase::Instantiated {
                raw.reset()?;
            }
            raw.setup_experiment(t0, None)?;
            let spec = self.fmu.spec();
            let map = self.fmu.var_map();
            // Parameters and inputs with a start value in the description, or changed from it.
            // (An inexact Int64 / UInt64 start is left to the FMU: crate::exact.)
            let rows = self
                .settable
                .iter()
                .copied()
                .filter(|&i| (map[i].has_start && map[i].start_exact) || v[i] != spec.vars[i].start);
            let starts = self.start_rows.iter().copied().filter(|&i| v[i].to_bits() != spec.vars[i].start.to_bits());
            Self::send(raw, &groups(&self.fmu, rows.chain(starts)), v, &mut self.scratch)?;
            raw.enter_init(t0, None)?;
            raw.exit_init()?;
            Self::fetch(raw, &self.all_out, v, &mut self.scratch)
        })();
        drop(_g);
        if let Err(f) = r {
            self.phase = Phase::Failed;
            return Err(self.fail(f, t0));
        }
        self.phase = Phase::Stepping;
        self.first_h = None;
        self.read_all = false;
        for &i in &self.settable {
            self.sent[i] = v[i].to_bits();
        }
        Ok(())
    }

    fn evaluate(&mut self, t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let outs = if self.read_all { &self.all_out } else { &self.eval_out };
        if self.phase != Phase::Stepping || outs.is_empty() {
            return Ok(());
        }
        let g = guard(&self.fmu.call_lock);
        let raw = &mut self.raw;
        let io =
            Io { raw, inputs: &self.inputs, rows: &self.input_rows, sent: &mut self.sent, scratch: &mut self.scratch };
        let r = Self::push_inputs(io, v).and_then(|()| Self::fetch(raw, outs, v, &mut self.scratch));
        drop(g);
        if let Err(f) = r {
            self.phase = Phase::Failed;
            return Err(self.fail(f, t));
        }
        self.read_all = false;
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        if self.phase != Phase::Stepping {
            return Err(BlockError::Other(format!(
                "FMU {}: do_step at t = {t} s: the instance is not initialized or an earlier call failed",
                self.fmu.model_name()
            )));
        }
        let cs = &self.fmu.description().cs;
        if !cs.can_handle_variable_step {
            // Only a constant communication step is required (`canHandleVariableCommunication-
            // StepSize`, FMI 2.0.4 and 3.0.2 CoSimulation attributes); `DefaultExperiment
            // stepSize` is the *preferred* step (FMI 3.0.2 `stepSize`). It is the instance's
            // `sample_time`, from which the master derives the rate.
            match self.first_h {
                None => self.first_h = Some(h),
                Some(h0) if check_sample_step(h, h0).is_ok() => {}
                Some(h0) => {
                    return Err(BlockError::Other(format!(
                        "FMU {}: step size h = {h} s refused: the FMU cannot handle a variable communication step \
                         size and was stepped with {h0} s before",
                        self.fmu.model_name()
                    )))
                }
            }
        }
        if let Some(fis) = cs.fixed_internal_step {
            let q = (h / fis).round();
            if !(q >= 1.0 && (q * fis - h).abs() <= 1e-9 * h) {
                return Err(BlockError::Other(format!(
                    "FMU {}: step size h = {h} s refused: it is not a whole multiple of the FMU's \
                     fixedInternalStepSize = {fis} s",
                    self.fmu.model_name()
                )));
            }
        }
        let g = guard(&self.fmu.call_lock);
        let raw = &mut self.raw;
        let io =
            Io { raw, inputs: &self.inputs, rows: &self.input_rows, sent: &mut self.sent, scratch: &mut self.scratch };
        let r = Self::push_inputs(io, v).and_then(|()| {
            let end = raw.do_step(t, h)?;
            let outs = if end.is_some() { &self.all_out } else { &self.step_out };
            Self::fetch(raw, outs, v, &mut self.scratch).map(|()| end)
        });
        drop(g);
        match r {
            Ok(None) => Ok(()),
            Ok(Some(t_end)) => {
                self.phase = Phase::Ended;
                let reason = match self.fmu.version() {
                    crate::FmiVersion::Fmi2 => {
                        "fmi2DoStep returned Discard and fmi2GetBooleanStatus(fmi2Terminated) is true"
                    }
                    crate::FmiVersion::Fmi3 => "fmi3DoStep set terminateSimulation",
                };
                Err(BlockError::Terminated {
                    t: t_end,
                    reason: format!("FMU {}: {reason} (in the step from t = {t} s)", self.fmu.model_name()),
                })
            }
            Err(f) => {
                self.phase = Phase::Failed;
                Err(self.fail(f, t))
            }
        }
    }

    fn sample_time(&self) -> Option<f64> {
        self.fmu.sample_time()
    }

    /// `[phase, tag, …]`: tag 1 = serialized FMU state (`len`, then 4 bytes per
    /// value), 2 = FMU state kept inside the instance (its index), 0 = the FMU
    /// cannot get and set its state. A failed FMU call is the error.
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        out.push(match self.phase {
            Phase::Instantiated => 0.0,
            Phase::Stepping => 1.0,
            Phase::Failed => 2.0,
            Phase::Ended => 3.0,
        });
        let cs = &self.fmu.description().cs;
        if !cs.can_get_and_set_state {
            out.push(0.0);
            return Ok(());
        }
        let _g = guard(&self.fmu.call_lock);
        let raw = &mut self.raw;
        let r = if raw.can_serialize() {
            raw.state_bytes().map(|b| {
                out.push(1.0);
                out.push(b.len() as f64);
                out.extend(b.chunks(4).map(|c| {
                    let mut w = [0u8; 4];
                    w[..c.len()].copy_from_slice(c);
                    u32::from_le_bytes(w) as f64
                }));
            })
        } else {
            raw.keep_state().map(|i| {
                out.push(2.0);
                out.push(i as f64);
            })
        };
        drop(_g);
        r.map_err(|f| self.fail(f, f64::NAN))
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        let bad = || BlockError::Other(format!("FMU {}: the snapshot is not one of this FMU", self.fmu.model_name()));
        if s.len() < 2 {
            return Err(BlockError::BadState { expected: 2, got: s.len() });
        }
        let phase = match s[0] {
            0.0 => Phase::Instantiated,
            1.0 => Phase::Stepping,
            2.0 => Phase::Failed,
            3.0 => Phase::Ended,
            _ => return Err(bad()),
        };
        let _g = guard(&self.fmu.call_lock);
        let r = match (s[1], s.get(2).copied()) {
            (0.0, _) => {
                return Err(BlockError::Other(format!(
                    "FMU {}: snapshots are not possible for this instance: the FMU declares \
                     canGetAndSetFMUstate=\"false\"",
                    self.fmu.model_name()
                )))
            }
            (1.0, Some(len)) => {
                let len = len as usize;
                if s.len() != 3 + len.div_ceil(4) {
                    return Err(BlockError::BadState { expected: 3 + len.div_ceil(4), got: s.len() });
                }
                let mut bytes: Vec<u8> = s[3..].iter().flat_map(|&x| (x as u32).to_le_bytes()).collect();
                bytes.truncate(len);
                self.raw.set_state_bytes(&bytes)
            }
            (2.0, Some(i)) => self.raw.restore_kept(i as usize),
            _ => return Err(bad()),
        };
        drop(_g);
        if let Err(f) = r {
            self.phase = Phase::Failed;
            return Err(self.fail(f, f64::NAN));
        }
        self.phase = phase;
        self.first_h = None;
        // The FMU state carries its own inputs and parameters: send everything again, and
        // read every output at the next evaluation.
        self.sent.fill(NEVER);
        self.read_all = true;
        Ok(())
    }
}

impl Drop for FmuBlock {
    fn drop(&mut self) {
        let _g = guard(&self.fmu.call_lock);
        if matches!(self.phase, Phase::Stepping | Phase::Ended) {
            if let Err(f) = self.raw.terminate() {
                let msg = format!("{} {} while dropping the instance", f.function, f.outcome);
                let raw = &mut self.raw;
                raw.log().sink.record(LogRecord {
                    instance: self.name.clone(),
                    category: "torsion".into(),
                    level: Level::Warning,
                    message: msg,
                });
            }
        }
        drop(_g);
        self.fmu.release(&self.name);
    }
}
