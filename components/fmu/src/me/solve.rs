//! One communication interval of a Model Exchange instance: the solver between events
//! and the events themselves (see the module doc of [`crate::me`]).
#![forbid(unsafe_code)]

use super::{event_iteration, Continuous, MeStats, Method, SolverOptions, Stop};
use crate::abi::{Failure, RawInstance};
use diffsol::{
    BdfState, NalgebraLU, NalgebraMat, OdeBuilder, OdeEquations, OdeSolverMethod, OdeSolverStopReason, RkState,
    Tableau, Vector,
};
use std::cell::{Cell, RefCell};

type V = diffsol::NalgebraVec<f64>;
type LS = NalgebraLU<f64>;

/// The solver state kept between communication intervals (history, step size, order).
#[derive(Clone)]
pub(crate) enum Saved {
    Bdf(BdfState<V>),
    Rk(RkState<V>),
}

/// What [`advance`] needs besides the instance and its continuous part.
pub(crate) struct Ctx<'a> {
    pub opts: &'a SolverOptions,
    pub needs_step_call: bool,
    pub nominals: &'a mut Vec<f64>,
    pub stats: &'a mut MeStats,
    pub saved: &'a mut Option<Saved>,
}

/// How an integration ended.
enum Outcome {
    /// At the stop time.
    Reached,
    /// An event indicator changed sign (state event) at `cont.t`.
    StateEvent,
    /// `CompletedIntegratorStep` asked for event mode at `cont.t`.
    StepEvent,
}

/// Whether an indicator changed sign from `z0` to `z1` (or reached zero from a nonzero value).
fn crossed(z0: &[f64], z1: &[f64]) -> bool {
    z0.iter().zip(z1).any(|(&a, &b)| (a > 0.0 && b <= 0.0) || (a < 0.0 && b >= 0.0))
}

/// Set the FMU's time and states to `cont`'s.
fn put(raw: &mut RawInstance, cont: &Continuous) -> Result<(), Failure> {
    raw.set_time(cont.t)?;
    if !cont.x.is_empty() {
        raw.set_continuous_states(&cont.x)?;
    }
    Ok(())
}

/// Handle an event at `cont.t`: the FMU set to `cont` (the solver's last calls may have been
/// elsewhere, e.g. the root finder's at the step's end), the event iteration, a solver restart.
fn event(raw: &mut RawInstance, cont: &mut Continuous, ctx: &mut Ctx) -> Result<(), Stop> {
    put(raw, cont)?;
    event_iteration(raw, cont, ctx.nominals, ctx.opts.atol, false)?;
    *ctx.saved = None;
    if let Some(te) = cont.next_event.filter(|&te| te <= cont.t) {
        return Err(Stop::Call(Failure {
            function: "event iteration",
            outcome: format!("returned nextEventTime = {te} s, not after the current time {} s", cont.t),
            fatal: false,
        }));
    }
    Ok(())
}

/// Advance `cont` (and the FMU) to `t_end` with the inputs held; the FMU is left at
/// `t_end` with the states there, in continuous-time mode.
pub(crate) fn advance(raw: &mut RawInstance, cont: &mut Continuous, mut ctx: Ctx, t_end: f64) -> Result<(), Stop> {
    put(raw, cont)?;
    if !cont.z.is_empty() {
        // The inputs were set at this communication point: an indicator that changed sign
        // by them is an event now.
        let mut z = vec![0.0; cont.z.len()];
        raw.get_event_indicators(&mut z)?;
        if crossed(&cont.z, &z) {
            ctx.stats.state_events += 1;
            event(raw, cont, &mut ctx)?;
        } else {
            cont.z = z;
        }
    }
    while cont.t < t_end {
        let time_event = cont.next_event.filter(|&te| te <= t_end);
        let stop = time_event.unwrap_or(t_end);
        let outcome = if cont.x.is_empty() {
            cont.t = stop;
            raw.set_time(stop)?;
            if ctx.needs_step_call {
                let (ev, term) = raw.completed_integrator_step()?;
                if term {
                    return Err(Stop::Terminate(stop));
                }
                if ev {
                    ctx.stats.step_events += 1;
                    event(raw, cont, &mut ctx)?;
                    continue;
                }
            }
            if !cont.z.is_empty() {
                let mut z = vec![0.0; cont.z.len()];
                raw.get_event_indicators(&mut z)?;
                if crossed(&cont.z, &z) {
                    ctx.stats.state_events += 1;
                    event(raw, cont, &mut ctx)?;
                    continue;
                }
                cont.z = z;
            }
            Outcome::Reached
        } else {
            integrate(raw, cont, &mut ctx, stop)?
        };
        match outcome {
            Outcome::Reached if time_event.is_some() => {
                ctx.stats.time_events += 1;
                event(raw, cont, &mut ctx)?;
            }
            Outcome::Reached => {}
            Outcome::StateEvent => {
                ctx.stats.state_events += 1;
                event(raw, cont, &mut ctx)?;
            }
            Outcome::StepEvent => {
                ctx.stats.step_events += 1;
                event(raw, cont, &mut ctx)?;
            }
        }
    }
    put(raw, cont)?;
    raw.get_event_indicators(&mut cont.z)?;
    Ok(())
}

/// The FMU behind the solver's closures: calls, the first failure, and counters.
struct Rhs<'r> {
    raw: RefCell<&'r mut RawInstance>,
    failure: RefCell<Option<Failure>>,
    evals: Cell<u64>,
    /// Forward-difference Jacobian: (t, x, f(t, x)) of the last base point.
    base: RefCell<(f64, Vec<f64>, Vec<f64>)>,
}

impl Rhs<'_> {
    /// `out = f(t, x)` (`which` 0) or `z(t, x)` (1); NaN after a failed call (the solver then
    /// fails, and the failure is reported instead of the solver's message).
    fn call(&self, which: u8, t: f64, x: &[f64], out: &mut [f64]) {
        if self.failure.borrow().is_some() {
            out.fill(f64::NAN);
            return;
        }
        let mut raw = self.raw.borrow_mut();
        let r = raw.set_time(t).and_then(|()| raw.set_continuous_states(x)).and_then(|()| {
            if which == 0 {
                self.evals.set(self.evals.get() + 1);
                raw.get_derivatives(out)
            } else {
                raw.get_event_indicators(out)
            }
        });
        if let Err(f) = r {
            *self.failure.borrow_mut() = Some(f);
            out.fill(f64::NAN);
        }
    }

    /// `y = J v ≈ (f(t, x + σ v) − f(t, x)) / σ`, `σ = √ε · max(‖x‖∞, 1) / ‖v‖∞`; `f(t, x)` is
    /// kept across the columns of one Jacobian (same `t` and `x`).
    fn jac_vec(&self, t: f64, x: &[f64], v: &[f64], y: &mut [f64]) {
        let nv = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        if nv == 0.0 {
            y.fill(0.0);
            return;
        }
        {
            let mut b = self.base.borrow_mut();
            if b.0 != t || b.1 != x {
                let mut f = vec![0.0; x.len()];
                self.call(0, t, x, &mut f);
                *b = (t, x.to_vec(), f);
            }
        }
        let nx = x.iter().fold(1.0f64, |m, a| m.max(a.abs()));
        let sigma = f64::EPSILON.sqrt() * nx / nv;
        let xp: Vec<f64> = x.iter().zip(v).map(|(a, b)| a + sigma * b).collect();
        self.call(0, t, &xp, y);
        let b = self.base.borrow();
        for (yi, fi) in y.iter_mut().zip(&b.2) {
            *yi = (*yi - fi) / sigma;
        }
    }
}

/// Integrate from `cont.t` to `stop` (or to the first state or step event before it).
fn integrate(raw: &mut RawInstance, cont: &mut Continuous, ctx: &mut Ctx, stop: f64) -> Result<Outcome, Stop> {
    let (nx, nz) = (cont.x.len(), cont.z.len());
    let rhs = Rhs {
        raw: RefCell::new(raw),
        failure: RefCell::new(None),
        evals: Cell::new(0),
        base: RefCell::new((f64::NAN, Vec::new(), Vec::new())),
    };
    let x0 = cont.x.clone();
    let solver_err = |e: diffsol::error::DiffsolError, t: f64| Stop::Solver(e.to_string(), t);
    let t0 = cont.t;
    let problem = OdeBuilder::<NalgebraMat<f64>>::new()
        .t0(t0)
        .rtol(ctx.opts.rtol)
        .atol(cont.atol.iter().copied())
        .rhs_implicit(|x, _p, t, y| rhs.call(0, t, x, y), |x, _p, t, v, y| rhs.jac_vec(t, x, v, y))
        .init(move |_p, _t, y| y.copy_from_slice(&x0), nx)
        // Without indicators a constant 1 (never a root) keeps one problem type.
        .root(|x, _p, t, y| if nz == 0 { y.fill(1.0) } else { rhs.call(1, t, x, y) }, nz.max(1))
        .build()
        .map_err(|e| solver_err(e, t0))?;
    let mut drive = Drive { rhs: &rhs, cont, stop, max_step: ctx.opts.max_step, needs_step_call: ctx.needs_step_call };
    let saved = ctx.saved.take();
    let restart = saved.is_none();
    let (outcome, steps, keep) = match (ctx.opts.method, saved) {
        (Method::Bdf, s) => {
            let state = match s {
                Some(Saved::Bdf(s)) => s,
                _ => problem.bdf_state::<LS>().map_err(|e| solver_err(e, t0))?,
            };
            let mut s = problem.bdf_solver::<LS>(state).map_err(|e| solver_err(e, t0))?;
            let r = drive.run(&mut s);
            let steps = s.get_statistics().number_of_steps;
            (r, steps, Saved::Bdf(s.into_state()))
        }
        (Method::Tsit45, s) => {
            let state = match s {
                Some(Saved::Rk(s)) => s,
                _ => problem.rk_state(&Tableau::<f64>::tsit45()).map_err(|e| solver_err(e, t0))?,
            };
            let mut s = problem.tsit45_solver(state).map_err(|e| solver_err(e, t0))?;
            let r = drive.run(&mut s);
            let steps = s.get_statistics().number_of_steps;
            (r, steps, Saved::Rk(s.into_state()))
        }
    };
    ctx.stats.steps += steps as u64;
    ctx.stats.rhs_evals += rhs.evals.get();
    ctx.stats.restarts += u64::from(restart);
    let outcome = outcome?;
    if matches!(outcome, Outcome::Reached) {
        *ctx.saved = Some(keep);
    }
    Ok(outcome)
}

/// The step loop of one integration, for any diffsol method.
struct Drive<'c, 'r> {
    rhs: &'c Rhs<'r>,
    cont: &'c mut Continuous,
    stop: f64,
    max_step: Option<f64>,
    needs_step_call: bool,
}

impl Drive<'_, '_> {
    fn chunk_end(&self, t: f64) -> f64 {
        match self.max_step {
            Some(h) if t + h < self.stop => t + h,
            _ => self.stop,
        }
    }

    fn take(&mut self, t: f64, y: &V) {
        self.cont.t = t;
        self.cont.x.copy_from_slice(&y.clone_as_vec());
    }

    fn run<'a, Eqn, S>(&mut self, s: &mut S) -> Result<Outcome, Stop>
    where
        Eqn: OdeEquations<T = f64, V = V> + 'a,
        S: OdeSolverMethod<'a, Eqn>,
    {
        let solver_err = |e: diffsol::error::DiffsolError, t: f64| Stop::Solver(e.to_string(), t);
        let mut end = self.chunk_end(s.state().t);
        s.set_stop_time(end).map_err(|e| solver_err(e, self.cont.t))?;
        loop {
            let r = s.step();
            if let Some(f) = self.rhs.failure.borrow_mut().take() {
                return Err(Stop::Call(f));
            }
            let t_now = s.state().t;
            match r.map_err(|e| solver_err(e, t_now))? {
                OdeSolverStopReason::RootFound(tr, _) => {
                    s.state_mut_back(tr).map_err(|e| solver_err(e, tr))?;
                    let y = s.state().y.clone();
                    self.take(tr, &y);
                    return Ok(Outcome::StateEvent);
                }
                reason => {
                    let y = s.state().y.clone();
                    self.take(t_now, &y);
                    if self.needs_step_call {
                        let mut raw = self.rhs.raw.borrow_mut();
                        put(&mut raw, self.cont)?;
                        let (ev, term) = raw.completed_integrator_step()?;
                        if term {
                            return Err(Stop::Terminate(t_now));
                        }
                        if ev {
                            return Ok(Outcome::StepEvent);
                        }
                    }
                    if matches!(reason, OdeSolverStopReason::TstopReached) {
                        if end >= self.stop {
                            self.cont.t = self.stop;
                            return Ok(Outcome::Reached);
                        }
                        end = self.chunk_end(t_now);
                        s.set_stop_time(end).map_err(|e| solver_err(e, t_now))?;
                    }
                }
            }
        }
    }
}
