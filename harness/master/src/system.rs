//! [`System`]: the built co-simulation and its fixed-step multi-rate step loop.
//!
//! Everything is resolved to indices when the system is built; the step loop
//! walks precomputed arrays, calls the blocks through [`Instance::parts`] and
//! copies plain `f64`s — no allocation, no name lookups, no hash maps.

use crate::error::Error;
use crate::manipulate::Manipulator;
use crate::observe::{Handle, Observer};
use crate::schedule::{Conn, Op};
pub use crate::state::Coupling;
pub(crate) use crate::state::{grid_step, Core, InstInfo, JConn};
use crate::state::{non_finite, At, Seen};
use crate::view::{path_of, split_path, SystemMut, SystemView, VarId};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};
use torsion_core::{Instance, Num, Snapshot};

#[inline(always)]
fn active(rate: u32, k: u64) -> bool {
    rate == 1 || k % rate as u64 == 0
}

/// Look at connection `src.src_vr → dst.dst_vr` and, with `copy`, transfer it.
/// A non-finite value is refused here, where it would leave its instance (the
/// rest is swept by [`Core::sweep`]).
#[inline(always)]
fn transfer(insts: &mut [Instance], info: &[InstInfo], c: &Conn, at: At, copy: bool) -> Result<(), Error> {
    let x = insts[c.src as usize].values()[c.src_vr as usize];
    if !x.is_finite() {
        return Err(non_finite(insts, info, (c.src, c.src_vr, x), at, Seen::Leaving));
    }
    if copy {
        insts[c.dst as usize].parts().1[c.dst_vr as usize] = x;
    }
    Ok(())
}

impl Core {
    /// Gauss–Seidel communication-point phase at step `k`.
    pub(crate) fn comm_gs(&mut self, k: u64) -> Result<(), Error> {
        let t = self.time_at(k);
        let at = self.at(k);
        let Core { insts, info, gs_ops, .. } = self;
        for op in gs_ops.iter() {
            match *op {
                Op::Copy { c, rate } => transfer(insts, info, &c, at, active(rate, k))?,
                Op::Eval { inst, rate } => {
                    if active(rate, k) {
                        insts[inst as usize].evaluate_unchecked(t)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// Jacobi communication-point phase at step `k`: evaluate feedthrough
    /// outputs with the inputs as they are (from the previous transfer), then transfer.
    pub(crate) fn comm_jacobi(&mut self, k: u64) -> Result<(), Error> {
        let t = self.time_at(k);
        let at = self.at(k);
        let Core { insts, info, jconns, .. } = self;
        for (inst, inf) in insts.iter_mut().zip(info.iter()) {
            if inf.ft && active(inf.rate, k) {
                inst.evaluate_unchecked(t)?;
            }
        }
        for j in jconns.iter() {
            transfer(insts, info, &j.c, at, j.period == 1 || k % j.period == 0)?;
        }
        Ok(())
    }

    pub(crate) fn comm(&mut self, k: u64) -> Result<(), Error> {
        match self.coupling {
            Coupling::GaussSeidel => self.comm_gs(k),
            Coupling::Jacobi => self.comm_jacobi(k),
        }
    }

    /// `do_step(t_k, m·h)` of every instance active at `k`, in two phases: every step is
    /// posted ([`Instance::post_step_unchecked`]; a native block completes it there), then
    /// the posted ones are finished in instance order (the isolated FMUs of one host make
    /// one exchange for all their steps). A slow instance's new outputs and locals are kept
    /// in `pending` and its held values stay visible until the end of its macro step. The
    /// error is the first in instance order; the steps posted before it are finished first.
    pub(crate) fn do_steps(&mut self, k: u64) -> Result<(), Error> {
        let (t, t1) = (self.time_at(k), self.time_at(k + 1));
        let h = self.h;
        let Core { insts, info, outs, held, pending, t0, end, posted, .. } = self;
        let t_end = |m: u32| *t0 + ((k + m as u64) as i64 as f64) * h;
        posted.clear();
        let mut failed = None;
        for (i, (inst, inf)) in insts.iter_mut().zip(info.iter()).enumerate() {
            let m = inf.rate;
            let r = if m == 1 {
                inst.post_step_unchecked(t, h, t1)
            } else if k % m as u64 == 0 {
                let r = inf.outs.0 as usize..inf.outs.1 as usize;
                let v = inst.parts().1;
                for (x, &j) in held[r.clone()].iter_mut().zip(&outs[r]) {
                    *x = v[j as usize];
                }
                inst.post_step_unchecked(t, m as f64 * h, t_end(m))
            } else {
                continue;
            };
            let done = match r {
                Ok(true) => {
                    posted.push(i as u32);
                    continue;
                }
                Ok(false) => Ok(()),
                Err(e) => ending(e, inst, inf, k + m as u64, if m == 1 { t1 } else { t_end(m) }, end),
            };
            match done {
                Ok(()) if m != 1 => keep_pending(inst, inf, outs, held, pending),
                Ok(()) => {}
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
        let mut first = None;
        for &i in posted.iter() {
            let (inst, inf) = (&mut insts[i as usize], &info[i as usize]);
            let m = inf.rate;
            let te = if m == 1 { t1 } else { t_end(m) };
            let r = inst.finish_step_unchecked(t, te).or_else(|e| ending(e, inst, inf, k + m as u64, te, end));
            match r {
                Ok(()) if m != 1 => keep_pending(inst, inf, outs, held, pending),
                Ok(()) => {}
                Err(e) => {
                    first.get_or_insert(e);
                }
            }
        }
        // The posted instances come before the one whose post failed.
        match first.or(failed) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Publish the pending outputs of slow instances whose macro step ends at `k`.
    pub(crate) fn publish(&mut self, k: u64) {
        let Core { insts, info, outs, pending, slow, .. } = self;
        for &i in slow.iter() {
            let inf = info[i as usize];
            if k % inf.rate as u64 == 0 {
                let r = inf.outs.0 as usize..inf.outs.1 as usize;
                let v = insts[i as usize].parts().1;
                for (&p, &j) in pending[r.clone()].iter().zip(&outs[r]) {
                    v[j as usize] = p;
                }
            }
        }
    }

    /// The end-of-run check: every output and local of every instance finite,
    /// and the kept-aside outputs of slow instances. Values that leave an
    /// instance (connections, recorders) are checked as they leave, at their
    /// step; this sweep catches the ones nobody reads, if still non-finite.
    pub(crate) fn sweep(&self) -> Result<(), Error> {
        let at = self.at(self.k);
        let Core { insts, info, outs, pending, slow, .. } = self;
        for (i, (inst, inf)) in insts.iter().zip(info.iter()).enumerate() {
            let v = inst.values();
            if let Some(&j) =
                outs[inf.outs.0 as usize..inf.outs.1 as usize].iter().find(|&&j| !v[j as usize].is_finite())
            {
                return Err(non_finite(insts, info, (i as u32, j, v[j as usize]), at, Seen::RunEnd));
            }
        }
        for &i in slow.iter() {
            let r = info[i as usize].outs;
            for (&x, &j) in pending[r.0 as usize..r.1 as usize].iter().zip(&outs[r.0 as usize..r.1 as usize]) {
                if !x.is_finite() {
                    return Err(non_finite(insts, info, (i, j, x), at, Seen::Pending));
                }
            }
        }
        Ok(())
    }
}

/// After the step of slow instance `inst`: its new outputs and locals go to `pending`, its
/// held (pre-step) values back into its value vector.
#[inline]
fn keep_pending(inst: &mut Instance, inf: &InstInfo, outs: &[u32], held: &[f64], pending: &mut [f64]) {
    let r = inf.outs.0 as usize..inf.outs.1 as usize;
    let v = inst.parts().1;
    for ((p, x), &j) in pending[r.clone()].iter_mut().zip(&held[r.clone()]).zip(&outs[r]) {
        *p = v[j as usize];
        v[j as usize] = *x;
    }
}

/// `Ok` when `e` is the end of the simulation asked by a non-strict instance (kept in
/// `end`, the first one wins; the run ends at step `step`), else `e`.
#[cold]
#[inline(never)]
fn ending(
    e: torsion_core::Error,
    inst: &Instance,
    inf: &InstInfo,
    step: u64,
    time: f64,
    end: &mut Option<Ended>,
) -> Result<(), Error> {
    match e {
        torsion_core::Error::Block { source: torsion_core::BlockError::Terminated { t, reason }, .. }
            if !inf.strict =>
        {
            let e = Ended {
                instance: inst.name().to_string(),
                kind: inst.kind().to_string(),
                time,
                step,
                reached: t,
                reason,
            };
            end.get_or_insert(e);
            Ok(())
        }
        e => Err(e.into()),
    }
}

/// An instance ended the simulation (a [`torsion_core::BlockError::Terminated`] of its
/// `do_step`, e.g. an FMU's request): the run stopped at the communication point `time`, the
/// end of that instance's step, after computing and observing it.
#[derive(Debug, Clone, PartialEq)]
pub struct Ended {
    /// The instance that ended it.
    pub instance: String,
    /// Its block kind (`FMU <modelIdentifier>` for an FMU).
    pub kind: String,
    /// The communication point the run ended at (s): `t0 + step·h`.
    pub time: f64,
    /// Its base step count.
    pub step: u64,
    /// The time the instance reports it reached (s): an FMU's last successful time, which
    /// may lie before `time` (the recorded row at `time` then holds its values at `reached`).
    pub reached: f64,
    /// Why, in the instance's words.
    pub reason: String,
}

impl std::fmt::Display for Ended {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "instance '{}' ({}) ended the simulation at t = {} s", self.instance, self.kind, Num(self.time))?;
        if self.reached != self.time {
            write!(f, " (it reached t = {} s)", Num(self.reached))?;
        }
        write!(f, ": {}", self.reason)
    }
}

/// Result of a run call.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Base steps taken by this call.
    pub steps: u64,
    /// Base step count after the call.
    pub step_count: u64,
    /// Time after the call (`t0 + step_count·h`).
    pub time: f64,
    /// Wall-clock time of the call.
    pub wall: Duration,
    /// An instance ended the simulation during this call: the run stopped there (before the
    /// target time), and later run calls are refused ([`Error::Ended`]).
    pub ended: Option<Ended>,
}

/// Everything needed to continue a system from a communication point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SystemSnapshot {
    /// Base step count `k`.
    pub step: u64,
    /// Instance names in insertion order (checked on restore).
    pub names: Vec<String>,
    /// State of each instance, in insertion order.
    pub instances: Vec<Snapshot>,
    /// Pending (not yet published) outputs of slow instances.
    pub pending: Vec<f64>,
}

/// A built co-simulation: instances, connections, rates, schedule, observers
/// and manipulators. Made by [`crate::SystemBuilder::build`].
pub struct System {
    pub(crate) core: Core,
    pub(crate) observers: Vec<Option<Box<dyn Observer>>>,
    pub(crate) manipulators: Vec<Option<Box<dyn Manipulator>>>,
    pub(crate) id: u64,
    pub(crate) failed: Option<(u64, String)>,
    pub(crate) terminated: bool,
    /// An instance ended the simulation (at a step already reached).
    pub(crate) ended: Option<Ended>,
}

impl System {
    /// Current communication point `t_k = t0 + k·h` (computed, never accumulated).
    pub fn time(&self) -> f64 {
        self.core.time_at(self.core.k)
    }
    /// Base steps taken since `t0`.
    pub fn step_count(&self) -> u64 {
        self.core.k
    }
    /// Base step `h` (s).
    pub fn base_step(&self) -> f64 {
        self.core.h
    }
    /// Start time `t0` (s).
    pub fn start_time(&self) -> f64 {
        self.core.t0
    }
    /// Coupling mode.
    pub fn coupling(&self) -> Coupling {
        self.core.coupling
    }
    /// Read-only view (the one observers get).
    pub fn view(&self) -> SystemView<'_> {
        SystemView { core: &self.core }
    }

    /// The evaluate calls of one Gauss–Seidel communication point, by instance
    /// name (an instance with independent feedthrough paths on an
    /// instance-level cycle appears twice). For Jacobi: the feedthrough instances.
    pub fn evaluation_order(&self) -> Vec<&str> {
        let c = &self.core;
        match c.coupling {
            Coupling::GaussSeidel => c
                .gs_ops
                .iter()
                .filter_map(|op| match op {
                    Op::Eval { inst, .. } => Some(c.insts[*inst as usize].name()),
                    Op::Copy { .. } => None,
                })
                .collect(),
            Coupling::Jacobi => c.insts.iter().zip(&c.info).filter(|(_, f)| f.ft).map(|(i, _)| i.name()).collect(),
        }
    }
    /// Step multiple of an instance.
    pub fn rate(&self, instance: &str) -> Option<u32> {
        self.core.names.get(instance).map(|i| self.core.info[i].rate)
    }
    /// Warnings about the system's meaning (empty when there is nothing to say): under
    /// [`Coupling::Jacobi`] a sampled instance with direct feedthrough whose feedthrough
    /// inputs are connected evaluates its outputs at `t_k` with the inputs of the previous
    /// transfer while its `do_step` from `t_k` uses the new ones — a sampled controller then
    /// computes its output from one sample and updates its state from another. Blocks that
    /// keep their meaning with stale inputs ([`torsion_core::Block::tolerates_stale_input`],
    /// the `Encoder`) are not reported.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.core.coupling != Coupling::Jacobi {
            return out;
        }
        let conns = self.connections();
        for inst in &self.core.insts {
            if inst.sample_time().is_none() || inst.tolerates_stale_input() {
                continue;
            }
            let spec = inst.spec();
            let mut ft: Vec<&str> = Vec::new();
            for v in &spec.vars {
                for &d in &v.depends_on {
                    let n = spec.vars[d as usize].name.as_ref();
                    if !ft.contains(&n) {
                        ft.push(n);
                    }
                }
            }
            let stale: Vec<String> = conns
                .iter()
                .filter(|(_, to)| to.split_once('.').is_some_and(|(i, v)| i == inst.name() && ft.contains(&v)))
                .map(|(from, to)| format!("{from} -> {to}"))
                .collect();
            if !stale.is_empty() {
                out.push(format!(
                    "instance '{}' ({}) is sampled with direct feedthrough: under Jacobi coupling its outputs at t_k \
                     are evaluated with the inputs of the previous transfer ({}) while its do_step from t_k uses the \
                     new ones, so its output and its state update see different samples",
                    inst.name(),
                    inst.kind(),
                    stale.join(", ")
                ));
            }
        }
        out
    }

    /// All connections as `(source path, destination path)`, in the order made.
    pub fn connections(&self) -> Vec<(String, String)> {
        let c = &self.core;
        c.conns
            .iter()
            .map(|x| {
                (
                    path_of(&c.insts, VarId { inst: x.src, vr: x.src_vr }),
                    path_of(&c.insts, VarId { inst: x.dst, vr: x.dst_vr }),
                )
            })
            .collect()
    }
    /// An instance by name (read-only; change values with [`System::set`]).
    pub fn instance(&self, name: &str) -> Option<&Instance> {
        self.core.names.get(name).map(|i| &self.core.insts[i])
    }
    /// Instance names in insertion order.
    pub fn instance_names(&self) -> Vec<&str> {
        self.core.insts.iter().map(|i| i.name()).collect()
    }
    /// Resolve `instance.variable` once for fast reads with [`System::value`].
    pub fn resolve(&self, path: &str) -> Result<VarId, Error> {
        self.view().resolve(path)
    }
    /// Value of a resolved variable.
    pub fn value(&self, id: VarId) -> f64 {
        self.view().value(id)
    }
    /// Value of `instance.variable` at the current communication point.
    pub fn get(&self, path: &str) -> Result<f64, Error> {
        self.view().get(path)
    }

    /// Set a parameter or an unconnected input through the checked instance API.
    /// Gauss–Seidel: the communication point at `t_k` is then recomputed, so
    /// `get` shows consistent values at once (observers have already seen
    /// `t_k`). Jacobi: the value is used from the next `do_step` on.
    pub fn set(&mut self, path: &str, value: f64) -> Result<(), Error> {
        self.ensure_running()?;
        let (i, v) = split_path(path)?;
        let id = crate::view::resolve_in(&self.core.insts, &self.core.names, i, v)?;
        self.core.set_checked(id, value)?;
        if self.core.coupling == Coupling::GaussSeidel {
            self.recompute()?;
        }
        Ok(())
    }

    fn ensure_running(&self) -> Result<(), Error> {
        if self.terminated {
            return Err(Error::Terminated);
        }
        if let Some(e) = &self.ended {
            return Err(Error::Ended { instance: e.instance.clone(), time: e.time, step: e.step });
        }
        if let Some((step, cause)) = &self.failed {
            return Err(Error::Failed { step: *step, cause: cause.clone() });
        }
        Ok(())
    }

    /// Fail the system on a runtime error (not on an observer's I/O error); a
    /// non-finite value also fails the instance it belongs to.
    #[cold]
    fn guard<T>(&mut self, r: Result<T, Error>) -> Result<T, Error> {
        if let Err(e) = &r {
            if !matches!(e, Error::Io { .. } | Error::Csv { .. } | Error::Other(_) | Error::Recorder { .. }) {
                self.failed = Some((self.core.k, e.to_string()));
            }
            if let Error::NonFinite { instance, .. } = e {
                if let Some(inst) = self.core.insts.iter_mut().find(|i| i.name() == instance) {
                    inst.fail();
                }
            }
        }
        r
    }

    /// Gauss–Seidel: recompute the communication point at the current step
    /// (after a set), then sweep as at the end of a run call.
    fn recompute(&mut self) -> Result<(), Error> {
        let k = self.core.k;
        let r = self.core.comm_gs(k).and_then(|_| self.core.sweep());
        self.guard(r)
    }

    fn run_manipulators(&mut self, k: u64) -> Result<(), Error> {
        let t = self.core.time_at(k);
        for m in self.manipulators.iter_mut().flatten() {
            m.before(k, t, &mut SystemMut { core: &mut self.core })?;
        }
        Ok(())
    }

    fn run_observers(&mut self, k: u64) -> Result<(), Error> {
        let t = self.core.time_at(k);
        let view = SystemView { core: &self.core };
        for o in self.observers.iter_mut().flatten() {
            o.observe(k, t, &view)?;
        }
        Ok(())
    }

    fn pause_observers(&mut self) -> Result<(), Error> {
        let k = self.core.k;
        let t = self.core.time_at(k);
        let view = SystemView { core: &self.core };
        for o in self.observers.iter_mut().flatten() {
            o.pause(k, t, &view)?;
        }
        Ok(())
    }

    /// The initial communication point at build (after every instance is initialized).
    pub(crate) fn start(&mut self) -> Result<(), Error> {
        let view = SystemView { core: &self.core };
        for m in self.manipulators.iter_mut().flatten() {
            m.attach(&view)?;
        }
        match self.core.coupling {
            Coupling::GaussSeidel => {
                self.run_manipulators(0)?;
                self.core.comm_gs(0)?;
            }
            Coupling::Jacobi => {
                // libcosim: N iterations of (outputs with current inputs, transfer), then one more.
                for _ in 0..=self.core.insts.len() {
                    self.core.comm_jacobi(0)?;
                }
            }
        }
        self.core.sweep()?;
        let view = SystemView { core: &self.core };
        for o in self.observers.iter_mut().flatten() {
            o.attach(&view)?;
            o.observe(0, view.time(), &view)?;
        }
        Ok(())
    }

    /// One base step `k → k+1`, without the run checks.
    #[inline]
    fn step_inner(&mut self) -> Result<(), Error> {
        let k = self.core.k;
        let jacobi = self.core.coupling == Coupling::Jacobi;
        if jacobi && !self.manipulators.is_empty() {
            self.run_manipulators(k)?;
        }
        self.core.do_steps(k)?;
        let k = k + 1;
        self.core.k = k;
        if !self.core.slow.is_empty() {
            self.core.publish(k);
        }
        if !jacobi && !self.manipulators.is_empty() {
            self.run_manipulators(k)?;
        }
        self.core.comm(k)?;
        if !self.observers.is_empty() {
            self.run_observers(k)?;
        }
        Ok(())
    }

    /// One base step.
    pub fn step(&mut self) -> Result<RunResult, Error> {
        let target = self.core.k + 1;
        self.run_to(target)
    }

    /// `n` base steps.
    pub fn run_steps(&mut self, n: u64) -> Result<RunResult, Error> {
        let target = self.core.k.saturating_add(n);
        self.run_to(target)
    }

    /// Step until `time() == t_end`: `t_end` must be `t0 + K·h` (within 1e-9
    /// relative) and not before the current time.
    pub fn run_until(&mut self, t_end: f64) -> Result<RunResult, Error> {
        self.ensure_running()?;
        let target = grid_step(t_end, self.core.t0, self.core.h, "end time")?;
        if target < self.core.k {
            return Err(Error::InThePast { what: "end time", t: t_end, now: self.time() });
        }
        self.run_to(target)
    }

    fn run_to(&mut self, target: u64) -> Result<RunResult, Error> {
        self.ensure_running()?;
        let start = Instant::now();
        let k0 = self.core.k;
        while self.core.k < target {
            if let Err(e) = self.step_inner() {
                return self.guard(Err(e));
            }
            if self.core.end.as_ref().is_some_and(|e| self.core.k >= e.step) {
                self.ended = self.core.end.take();
                break;
            }
        }
        let r = self.core.sweep().and_then(|_| self.pause_observers());
        self.guard(r)?;
        Ok(RunResult {
            steps: self.core.k - k0,
            step_count: self.core.k,
            time: self.time(),
            wall: start.elapsed(),
            ended: self.ended.clone(),
        })
    }

    /// Add an observer; it is attached and observes the current point at once.
    pub fn add_observer<T: Observer>(&mut self, mut obs: T) -> Result<Handle<T>, Error> {
        let view = SystemView { core: &self.core };
        obs.attach(&view)?;
        obs.observe(self.core.k, view.time(), &view)?;
        self.observers.push(Some(Box::new(obs)));
        Ok(Handle::new(self.observers.len() - 1, self.id))
    }

    /// Add a manipulator. Gauss–Seidel: it runs at once for the current step and
    /// the communication point is recomputed; Jacobi: it first runs before the next `do_step`.
    pub fn add_manipulator<T: Manipulator>(&mut self, mut m: T) -> Result<Handle<T>, Error> {
        self.ensure_running()?;
        m.attach(&SystemView { core: &self.core })?;
        if self.core.coupling == Coupling::GaussSeidel {
            let k = self.core.k;
            let t = self.time();
            m.before(k, t, &mut SystemMut { core: &mut self.core })?;
            self.recompute()?;
        }
        self.manipulators.push(Some(Box::new(m)));
        Ok(Handle::new(self.manipulators.len() - 1, self.id))
    }

    /// The observer behind a handle.
    pub fn observer<T: Observer>(&self, h: Handle<T>) -> Option<&T> {
        if h.sys != self.id {
            return None;
        }
        let o: &dyn Observer = self.observers.get(h.slot)?.as_deref()?;
        o.as_any().downcast_ref::<T>()
    }
    /// The observer behind a handle, mutably.
    pub fn observer_mut<T: Observer>(&mut self, h: Handle<T>) -> Option<&mut T> {
        if h.sys != self.id {
            return None;
        }
        let o: &mut dyn Observer = self.observers.get_mut(h.slot)?.as_deref_mut()?;
        o.as_any_mut().downcast_mut::<T>()
    }
    /// Remove an observer and give it back (e.g. a [`crate::StreamRecorder`] to get its writer).
    pub fn take_observer<T: Observer>(&mut self, h: Handle<T>) -> Option<T> {
        self.observer::<T>(h)?;
        let b = self.observers[h.slot].take()?;
        b.into_any().downcast::<T>().ok().map(|b| *b)
    }
    /// The manipulator behind a handle.
    pub fn manipulator<T: Manipulator>(&self, h: Handle<T>) -> Option<&T> {
        if h.sys != self.id {
            return None;
        }
        let m: &dyn Manipulator = self.manipulators.get(h.slot)?.as_deref()?;
        m.as_any().downcast_ref::<T>()
    }
    /// Remove a manipulator and give it back.
    pub fn take_manipulator<T: Manipulator>(&mut self, h: Handle<T>) -> Option<T> {
        self.manipulator::<T>(h)?;
        let b = self.manipulators[h.slot].take()?;
        b.into_any().downcast::<T>().ok().map(|b| *b)
    }

    /// Snapshot of every instance plus the step count and pending slow outputs;
    /// fails when an instance cannot hand out its state (an imported FMU's failed call).
    pub fn snapshot(&mut self) -> Result<SystemSnapshot, Error> {
        Ok(SystemSnapshot {
            step: self.core.k,
            names: self.core.insts.iter().map(|i| i.name().to_string()).collect(),
            instances: self.core.insts.iter_mut().map(|i| i.snapshot()).collect::<Result<_, _>>()?,
            pending: self.core.pending.clone(),
        })
    }

    /// Go back (or forward) to a snapshot of this system; clears a failure.
    /// Observers are not rewound: a [`crate::Recorder`] drops its rows after the
    /// restored step when recording resumes.
    pub fn restore(&mut self, s: &SystemSnapshot) -> Result<(), Error> {
        let names: Vec<&str> = self.core.insts.iter().map(|i| i.name()).collect();
        if s.names != names || s.instances.len() != names.len() || s.pending.len() != self.core.pending.len() {
            return Err(Error::SnapshotMismatch {
                why: format!("snapshot of instances [{}], this system has [{}]", s.names.join(", "), names.join(", ")),
            });
        }
        for (inst, snap) in self.core.insts.iter_mut().zip(&s.instances) {
            inst.restore(snap)?;
        }
        self.core.pending.clone_from(&s.pending);
        self.core.k = s.step;
        self.core.end = None;
        self.failed = None;
        self.terminated = false;
        self.ended = None;
        Ok(())
    }

    /// Terminate every instance (FMI `Terminate`) and let observers finish.
    pub fn terminate(&mut self) -> Result<(), Error> {
        if self.terminated {
            return Err(Error::Terminated);
        }
        self.terminated = true;
        let mut first: Option<Error> = None;
        for inst in &mut self.core.insts {
            // A failed instance, and one that ended the simulation (already terminated).
            if matches!(inst.phase(), torsion_core::Phase::Failed | torsion_core::Phase::Terminated) {
                continue;
            }
            if let Err(e) = inst.terminate() {
                first.get_or_insert(e.into());
            }
        }
        let k = self.core.k;
        let t = self.time();
        let view = SystemView { core: &self.core };
        for o in self.observers.iter_mut().flatten() {
            if let Err(e) = o.finish(k, t, &view) {
                first.get_or_insert(e);
            }
        }
        first.map_or(Ok(()), Err)
    }
}
