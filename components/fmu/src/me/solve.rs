//! One communication interval of a Model Exchange instance: the solver between events
//! and the events themselves (see the module doc of [`crate::me`]).
#![forbid(unsafe_code)]

use super::{event_iteration, Continuous, MeStats, Method, SolverOptions, Stop};
use crate::abi::{Failure, RawInstance};
use diffsol::{
    Bdf, BdfState, ConstantOp, ExplicitRk, NalgebraContext, NalgebraLU, NalgebraMat, NonLinearOp, NonLinearOpJacobian,
    OdeBuilder, OdeEquations, OdeEquationsRef, OdeSolverMethod, OdeSolverProblem, OdeSolverStopReason, Op, RkState,
    Tableau, UnitCallable, Vector,
};
use std::sync::{Arc, Mutex, MutexGuard};

type V = diffsol::NalgebraVec<f64>;
type LS = NalgebraLU<f64>;
type M = NalgebraMat<f64>;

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
    pub saved: &'a mut Solver,
    /// The inputs changed at this communication point.
    pub inputs_changed: bool,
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
/// The event indicators now against `cont.z`: a sign change is a state event, handled by
/// [`event`] (`Ok(true)`); otherwise they become `cont.z` (`Ok(false)`).
fn indicator_event(raw: &Mutex<RawInstance>, cont: &mut Continuous, ctx: &mut Ctx) -> Result<bool, Stop> {
    if cont.z.is_empty() {
        return Ok(false);
    }
    let mut z = vec![0.0; cont.z.len()];
    guard(raw).get_event_indicators(&mut z)?;
    if crossed(&cont.z, &z) {
        ctx.stats.state_events += 1;
        event(raw, cont, ctx)?;
        return Ok(true);
    }
    cont.z = z;
    Ok(false)
}

fn event(raw: &Mutex<RawInstance>, cont: &mut Continuous, ctx: &mut Ctx) -> Result<(), Stop> {
    let mut raw = guard(raw);
    put(&mut raw, cont)?;
    event_iteration(&mut raw, cont, ctx.nominals, ctx.opts.atol, false)?;
    *ctx.saved = Solver::Restart;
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
pub(crate) fn advance(
    raw: &Arc<Mutex<RawInstance>>,
    cont: &mut Continuous,
    mut ctx: Ctx,
    t_end: f64,
) -> Result<(), Stop> {
    put(&mut guard(raw), cont)?;
    // The inputs were set at this communication point: an indicator that changed sign by them
    // is an event now.
    indicator_event(raw, cont, &mut ctx)?;
    while cont.t < t_end {
        let time_event = cont.next_event.filter(|&te| te <= t_end);
        let stop = time_event.unwrap_or(t_end);
        let outcome = if cont.x.is_empty() {
            cont.t = stop;
            guard(raw).set_time(stop)?;
            if ctx.needs_step_call {
                let (ev, term) = guard(raw).completed_integrator_step()?;
                if term {
                    return Err(Stop::Terminate(stop));
                }
                if ev {
                    ctx.stats.step_events += 1;
                    event(raw, cont, &mut ctx)?;
                    continue;
                }
            }
            if indicator_event(raw, cont, &mut ctx)? {
                continue;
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
    let mut raw = guard(raw);
    put(&mut raw, cont)?;
    raw.get_event_indicators(&mut cont.z)?;
    Ok(())
}

/// What the solver's operators share with the block: the FMU, the first failure, counters.
pub(crate) struct Aux {
    failure: Option<Failure>,
    evals: u64,
    /// Forward-difference Jacobian: (t, x, f(t, x)) of the last base point.
    base: (f64, Vec<f64>, Vec<f64>),
}

/// `ẋ = f(t, x)`, the event indicators `z(t, x)` and the initial state of one solver
/// (re)start, evaluated by the FMU behind the shared handle (the inputs are whatever the block
/// set last: held over each communication interval).
pub(crate) struct FmuEqn {
    raw: Arc<Mutex<RawInstance>>,
    aux: Mutex<Aux>,
    nx: usize,
    nz: usize,
    x0: V,
    p: V,
    ctx: NalgebraContext,
}

fn guard<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl FmuEqn {
    /// `out = f(t, x)` (`which` 0) or `z(t, x)` (1); NaN after a failed call (the solver then
    /// fails, and the failure is reported instead of the solver's message).
    fn call(&self, which: u8, t: f64, x: &[f64], out: &mut [f64]) {
        let mut aux = guard(&self.aux);
        if aux.failure.is_some() {
            out.fill(f64::NAN);
            return;
        }
        if which == 0 {
            aux.evals += 1;
        }
        let mut raw = guard(&self.raw);
        let r = raw.set_time(t).and_then(|()| raw.set_continuous_states(x)).and_then(|()| {
            if which == 0 {
                raw.get_derivatives(out)
            } else {
                raw.get_event_indicators(out)
            }
        });
        if let Err(f) = r {
            aux.failure = Some(f);
            out.fill(f64::NAN);
        }
    }

    /// `y = J v ≈ (f(t, x + σ v) − f(t, x)) / σ`, `σ = √ε · max(‖x‖∞, 1) / ‖v‖∞`; `f(t, x)` is
    /// kept across the columns of one Jacobian (same `t` and `x`, same inputs: the base is
    /// dropped at each communication point).
    fn jac_vec(&self, t: f64, x: &[f64], v: &[f64], y: &mut [f64]) {
        let nv = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        if nv == 0.0 {
            y.fill(0.0);
            return;
        }
        let fresh = {
            let aux = guard(&self.aux);
            aux.base.0 == t && aux.base.1 == x
        };
        if !fresh {
            let mut f = vec![0.0; x.len()];
            self.call(0, t, x, &mut f);
            guard(&self.aux).base = (t, x.to_vec(), f);
        }
        let nx = x.iter().fold(1.0f64, |m, a| m.max(a.abs()));
        let sigma = f64::EPSILON.sqrt() * nx / nv;
        let xp: Vec<f64> = x.iter().zip(v).map(|(a, b)| a + sigma * b).collect();
        self.call(0, t, &xp, y);
        let aux = guard(&self.aux);
        for (yi, fi) in y.iter_mut().zip(&aux.base.2) {
            *yi = (*yi - fi) / sigma;
        }
    }
}

/// The right-hand side, the indicators and the initial state as diffsol operators.
pub(crate) struct RhsOp<'a>(&'a FmuEqn);
pub(crate) struct RootOp<'a>(&'a FmuEqn);
pub(crate) struct InitOp<'a>(&'a FmuEqn);

macro_rules! op {
    ($t:ty, $nout:expr) => {
        impl Op for $t {
            type T = f64;
            type V = V;
            type M = M;
            type C = NalgebraContext;
            fn context(&self) -> &Self::C {
                &self.0.ctx
            }
            fn nstates(&self) -> usize {
                self.0.nx
            }
            fn nout(&self) -> usize {
                #[allow(clippy::redundant_closure_call)]
                ($nout)(self.0)
            }
            fn nparams(&self) -> usize {
                0
            }
        }
    };
}
op!(RhsOp<'_>, |e: &FmuEqn| e.nx);
// Without indicators a constant 1 (never a root) keeps one problem type.
op!(RootOp<'_>, |e: &FmuEqn| e.nz.max(1));
op!(InitOp<'_>, |e: &FmuEqn| e.nx);

impl NonLinearOp for RhsOp<'_> {
    fn call_inplace(&self, x: &V, t: f64, y: &mut V) {
        self.0.call(0, t, x.batch_as_slice(0), y.batch_as_mut_slice(0));
    }
}
impl NonLinearOpJacobian for RhsOp<'_> {
    fn jac_mul_inplace(&self, x: &V, t: f64, v: &V, y: &mut V) {
        self.0.jac_vec(t, x.batch_as_slice(0), v.batch_as_slice(0), y.batch_as_mut_slice(0));
    }
}
impl NonLinearOp for RootOp<'_> {
    fn call_inplace(&self, x: &V, t: f64, y: &mut V) {
        if self.0.nz == 0 {
            y.fill(1.0);
        } else {
            self.0.call(1, t, x.batch_as_slice(0), y.batch_as_mut_slice(0));
        }
    }
}
impl ConstantOp for InitOp<'_> {
    fn call_inplace(&self, _t: f64, y: &mut V) {
        y.copy_from(&self.0.x0);
    }
}

impl Op for FmuEqn {
    type T = f64;
    type V = V;
    type M = M;
    type C = NalgebraContext;
    fn context(&self) -> &Self::C {
        &self.ctx
    }
    fn nstates(&self) -> usize {
        self.nx
    }
    fn nout(&self) -> usize {
        self.nx
    }
    fn nparams(&self) -> usize {
        0
    }
}

impl<'a> OdeEquationsRef<'a> for FmuEqn {
    type Mass = UnitCallable<M>;
    type Rhs = RhsOp<'a>;
    type Root = RootOp<'a>;
    type Init = InitOp<'a>;
    type Out = UnitCallable<M>;
    type Reset = UnitCallable<M>;
}

impl OdeEquations for FmuEqn {
    fn rhs(&self) -> RhsOp<'_> {
        RhsOp(self)
    }
    fn mass(&self) -> Option<UnitCallable<M>> {
        None
    }
    fn root(&self) -> Option<RootOp<'_>> {
        Some(RootOp(self))
    }
    fn init(&self) -> InitOp<'_> {
        InitOp(self)
    }
    fn set_params(&mut self, p: &V) {
        self.p.copy_from(p);
    }
    fn get_params(&self, p: &mut V) {
        p.copy_from(&self.p);
    }
}

type Problem = OdeSolverProblem<FmuEqn>;

/// The running method, borrowing its problem (on the heap inside [`Live`]).
#[allow(clippy::large_enum_variant)]
pub(crate) enum Running<'a> {
    Bdf(Bdf<'a, FmuEqn, LS>),
    Rk(ExplicitRk<'a, FmuEqn>),
}

type MethodOf<'a> = Running<'a>;

self_cell::self_cell!(
    /// One diffsol solver kept across communication intervals with the problem it borrows
    /// (step size, order, history, count of equal steps, Jacobian and its LU).
    pub(crate) struct Live {
        owner: Problem,
        #[not_covariant]
        dependent: MethodOf,
    }
);

impl Live {
    /// The solver's state, for a snapshot.
    pub(crate) fn saved(&self) -> Saved {
        self.with_dependent(|_, m| match m {
            Running::Bdf(s) => Saved::Bdf(s.state_clone()),
            Running::Rk(s) => Saved::Rk(s.state_clone()),
        })
    }
    fn steps(&self) -> usize {
        self.with_dependent(|_, m| match m {
            Running::Bdf(s) => s.get_statistics().number_of_steps,
            Running::Rk(s) => s.get_statistics().number_of_steps,
        })
    }
}

/// Solver steps one communication interval may take before it is an error.
pub const MAX_STEPS_PER_INTERVAL: usize = 5000;

/// The solver of an instance: running, or a state to start one from (a snapshot's), or none.
///
/// `tsit45` keeps one solver across communication intervals (its step size goes on from
/// interval to interval; the solver restarts after events, `set_state` and tunable changes).
/// `bdf` starts a new solver from the kept state each interval: kept alive, diffsol's BDF
/// takes the steps of one solve (588 on the oscillator at `rtol` 1e-6, against 1208 per
/// interval on a 0.05 s grid), and its global error on the oscillator is then 70× the
/// tolerance (docs/fmi.md, "Accuracy"), beyond the 10× the tests hold.
#[derive(Default)]
#[allow(clippy::large_enum_variant)] // one per instance; `Saved` as the state kept before
pub(crate) enum Solver {
    /// Restart at the next step.
    #[default]
    Restart,
    /// Start from this state at the next step.
    From(Saved),
    /// Continue this one.
    Live(Box<Live>),
}

impl Solver {
    /// The state to keep for a snapshot (`None`: the next step restarts anyway).
    pub(crate) fn saved(&self) -> Option<Saved> {
        match self {
            Solver::Restart => None,
            Solver::From(s) => Some(s.clone()),
            Solver::Live(l) => Some(l.saved()),
        }
    }
}

/// Integrate from `cont.t` to `stop` (or to the first state or step event before it).
fn integrate(raw: &Arc<Mutex<RawInstance>>, cont: &mut Continuous, ctx: &mut Ctx, stop: f64) -> Result<Outcome, Stop> {
    let solver_err = |e: diffsol::error::DiffsolError, t: f64| Stop::Solver(e.to_string(), t);
    let t0 = cont.t;
    let mut live = match std::mem::take(ctx.saved) {
        Solver::Live(l) => l,
        from => {
            let saved = match from {
                Solver::From(s) => Some(s),
                _ => None,
            };
            ctx.stats.restarts += u64::from(saved.is_none());
            let (nx, nz) = (cont.x.len(), cont.z.len());
            let ctx0 = NalgebraContext::default();
            let eqn = FmuEqn {
                raw: raw.clone(),
                aux: Mutex::new(Aux { failure: None, evals: 0, base: (f64::NAN, Vec::new(), Vec::new()) }),
                nx,
                nz,
                x0: V::from_slice(&cont.x, ctx0),
                p: V::zeros(0, ctx0),
                ctx: ctx0,
            };
            let mut problem = OdeBuilder::<M>::new()
                .t0(t0)
                .rtol(ctx.opts.rtol)
                .atol(cont.atol.iter().copied())
                .build_from_eqn(eqn)
                .map_err(|e| solver_err(e, t0))?;
            // diffsol counts the steps of a solver's life; the bound is per interval (Drive).
            problem.ode_options.max_number_timesteps = usize::MAX;
            let method = ctx.opts.method;
            let l = Live::try_new(problem, |p| -> Result<Running<'_>, diffsol::error::DiffsolError> {
                Ok(match (method, saved) {
                    (Method::Bdf, s) => {
                        let state = match s {
                            Some(Saved::Bdf(s)) => s,
                            _ => p.bdf_state::<LS>()?,
                        };
                        Running::Bdf(p.bdf_solver::<LS>(state)?)
                    }
                    (Method::Tsit45, s) => {
                        let state = match s {
                            Some(Saved::Rk(s)) => s,
                            _ => p.rk_state(&Tableau::<f64>::tsit45())?,
                        };
                        Running::Rk(p.tsit45_solver(state)?)
                    }
                })
            })
            .map_err(|e| solver_err(e, t0))?;
            Box::new(l)
        }
    };
    let steps0 = live.steps();
    let (outcome, evals) = live.with_dependent_mut(|p, m| {
        // The inputs may have changed at this communication point: no difference base from before.
        guard(&p.eqn.aux).base.0 = f64::NAN;
        let mut drive = Drive {
            eqn: &p.eqn,
            cont: &mut *cont,
            stop,
            max_step: ctx.opts.max_step,
            needs_step_call: ctx.needs_step_call,
        };
        let r = match m {
            Running::Rk(s) if std::mem::take(&mut ctx.inputs_changed) => {
                // Tsit45 reuses the last stage's `f` as the next step's first (FSAL): after an
                // input jump that `f` is the old right-hand side's, so it is evaluated anew.
                let st = s.state_mut();
                let y = st.y.clone();
                RhsOp(&p.eqn).call_inplace(&y, *st.t, st.dy);
                drive.run(s)
            }
            Running::Bdf(s) => drive.run(s),
            Running::Rk(s) => drive.run(s),
        };
        let mut aux = guard(&p.eqn.aux);
        (r, std::mem::take(&mut aux.evals))
    });
    ctx.stats.steps += (live.steps() - steps0) as u64;
    ctx.stats.rhs_evals += evals;
    let outcome = outcome?;
    if matches!(outcome, Outcome::Reached) {
        *ctx.saved = match ctx.opts.method {
            // BDF starts a new solver from its state each interval (see `Solver`).
            Method::Bdf => Solver::From(live.saved()),
            Method::Tsit45 => Solver::Live(live),
        };
    }
    Ok(outcome)
}

/// The step loop of one integration, for any diffsol method.
struct Drive<'c> {
    eqn: &'c FmuEqn,
    cont: &'c mut Continuous,
    stop: f64,
    max_step: Option<f64>,
    needs_step_call: bool,
}

impl Drive<'_> {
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
        let mut steps = 0;
        loop {
            steps += 1;
            if steps > MAX_STEPS_PER_INTERVAL {
                let t = s.state().t;
                return Err(Stop::Solver(
                    format!(
                        "more than {MAX_STEPS_PER_INTERVAL} steps (the limit per communication interval) \
                         before t = {} s",
                        self.stop
                    ),
                    t,
                ));
            }
            let r = s.step();
            if let Some(f) = guard(&self.eqn.aux).failure.take() {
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
                        let mut raw = guard(&self.eqn.raw);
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
