//! Manipulators: scripted changes (set a parameter or an unconnected input at
//! a given step), a role separate from observers. They act through the checked
//! [`torsion_core::Instance`] setters ([`SystemMut::set`]).
//!
//! When a manipulator runs at step `k` depends on the coupling (see
//! `docs/architecture.md`): Gauss–Seidel runs it *before* the
//! communication-point phase at `t_k`, so the change is already visible in the
//! consistent values observed at `t_k`; Jacobi runs it after the observers, just
//! before the `do_step`s from `t_k` (libcosim's `step_commencing`), so it shows
//! in the outputs at `t_{k+1}`.

use crate::error::Error;
use crate::observe::AsAny;
use crate::view::{SystemMut, SystemView, VarId};

/// A role that changes the system between steps.
pub trait Manipulator: AsAny + Send {
    /// Called once when added to a system: resolve paths and times here.
    fn attach(&mut self, _sys: &SystemView<'_>) -> Result<(), Error> {
        Ok(())
    }
    /// Called once per communication point `k` (`t = t0 + k·h`), see the module doc for when.
    fn before(&mut self, k: u64, t: f64, sys: &mut SystemMut<'_>) -> Result<(), Error>;
}

/// A manipulator from a closure `|k, t, sys| -> Result<(), Error>`.
pub struct FnManipulator<F>(pub F);

impl<F> Manipulator for FnManipulator<F>
where
    F: FnMut(u64, f64, &mut SystemMut<'_>) -> Result<(), Error> + Send + 'static,
{
    fn before(&mut self, k: u64, t: f64, sys: &mut SystemMut<'_>) -> Result<(), Error> {
        (self.0)(k, t, sys)
    }
}

#[derive(Debug, Clone, Copy)]
enum When {
    Time(f64),
    Step(u64),
}

/// Scheduled sets: "at time `t` set `instance.var = value`".
///
/// Times must lie on the grid `t0 + k·h` (within 1e-9 relative) and not before
/// the time at which the manipulator is added. Several events at the same step
/// are applied in the order given. An event fires when the system passes its
/// step; after a `restore` to an earlier step, later events fire again.
#[derive(Debug, Clone, Default)]
pub struct ScheduledSet {
    wanted: Vec<(When, String, f64)>,
    events: Vec<(u64, VarId, f64)>,
    cursor: usize,
    last_k: Option<u64>,
}

impl ScheduledSet {
    /// No scheduled sets.
    pub fn new() -> Self {
        Self::default()
    }
    /// At time `t` (s) set `path` (`instance.variable`) to `value`.
    pub fn at(mut self, t: f64, path: &str, value: f64) -> Self {
        self.wanted.push((When::Time(t), path.to_string(), value));
        self
    }
    /// At base step `k` set `path` to `value`.
    pub fn at_step(mut self, k: u64, path: &str, value: f64) -> Self {
        self.wanted.push((When::Step(k), path.to_string(), value));
        self
    }
    /// Resolved events `(step, variable, value)` in firing order (after attach).
    pub fn events(&self) -> &[(u64, VarId, f64)] {
        &self.events
    }
}

impl Manipulator for ScheduledSet {
    fn attach(&mut self, sys: &SystemView<'_>) -> Result<(), Error> {
        let mut ev = Vec::with_capacity(self.wanted.len());
        for (when, path, value) in &self.wanted {
            let id = sys.resolve(path)?;
            let k = match *when {
                When::Step(k) => k,
                When::Time(t) => {
                    let k = crate::state::grid_step(t, sys.start_time(), sys.base_step(), "scheduled set time")?;
                    if k < sys.step_count() {
                        return Err(Error::InThePast { what: "scheduled set time", t, now: sys.time() });
                    }
                    k
                }
            };
            if k < sys.step_count() {
                return Err(Error::InThePast { what: "scheduled set step", t: sys.time_at(k), now: sys.time() });
            }
            ev.push((k, id, *value));
        }
        ev.sort_by_key(|e| e.0); // stable: same-step events keep their order
        self.events = ev;
        self.cursor = 0;
        self.last_k = None;
        Ok(())
    }

    fn before(&mut self, k: u64, _t: f64, sys: &mut SystemMut<'_>) -> Result<(), Error> {
        if self.last_k.is_none_or(|l| k <= l) {
            self.cursor = self.events.partition_point(|e| e.0 < k);
        }
        self.last_k = Some(k);
        while let Some(&(ke, id, value)) = self.events.get(self.cursor) {
            if ke > k {
                break;
            }
            if ke == k {
                sys.set(id, value)?;
            }
            self.cursor += 1;
        }
        Ok(())
    }
}
