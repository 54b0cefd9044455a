//! The data of a built system that the step loop works on and the views borrow: instances, rates,
//! connections, schedule, time grid; and where a non-finite value was found. [`crate::system`] steps it,
//! [`crate::view`] reads and sets through it; this module uses neither.

use crate::error::Error;
use crate::schedule::{Conn, Op};
use serde::{Deserialize, Serialize};
use torsion_core::{Causality, Instance};

/// How connections are coupled within one base step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// Sequential: instances are evaluated in feedthrough order and every
    /// input is copied from its source's value at the same `t_k` (no delay).
    #[default]
    GaussSeidel,
    /// Parallel (libcosim's fixed-step algorithm): outputs are taken as they
    /// are after the previous step — a feedthrough output is evaluated with its
    /// block's previous inputs — so each feedthrough block adds one base step
    /// of delay along a path. Algebraic loops are allowed (broken by the delay).
    Jacobi,
}

/// Per-instance data of the step loop.
#[derive(Debug, Clone, Copy)]
pub(crate) struct InstInfo {
    /// Step multiple `m`: the instance takes steps of `m·h` at `k % m == 0`.
    pub rate: u32,
    /// The spec declares direct feedthrough (only those are evaluated).
    pub ft: bool,
    /// Range in `outs` of its outputs and locals.
    pub outs: (u32, u32),
    /// Its ending the simulation is an error ([`crate::SystemBuilder::strict`]).
    pub strict: bool,
}

/// A Jacobi transfer, done at steps `k % period == 0` (`period = lcm(m_src, m_dst)`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct JConn {
    pub c: Conn,
    pub period: u64,
}

/// The data the step loop works on (views borrow this).
pub(crate) struct Core {
    pub insts: Vec<Instance>,
    /// The instances' indices by name.
    pub names: crate::view::Names,
    pub info: Vec<InstInfo>,
    /// Value references of the outputs and locals, per instance (ranges in
    /// `info`): what a slow instance holds and publishes, and what the
    /// end-of-run check sweeps.
    pub outs: Vec<u32>,
    /// Scratch: pre-step outputs/locals of a slow instance (indexed like `outs`).
    pub held: Vec<f64>,
    /// Post-step outputs/locals of slow instances, published at the end of their macro step.
    pub pending: Vec<f64>,
    /// Instances with rate > 1.
    pub slow: Vec<u32>,
    pub conns: Vec<Conn>,
    /// `driver[i][vr]`: index in `conns` of the connection into that input.
    pub driver: Vec<Vec<Option<u32>>>,
    /// The Gauss–Seidel communication point as one operation list.
    pub gs_ops: Vec<Op>,
    pub jconns: Vec<JConn>,
    pub coupling: Coupling,
    pub h: f64,
    pub t0: f64,
    pub k: u64,
    /// An instance ended the simulation; the run ends at step `end.step`.
    pub end: Option<crate::system::Ended>,
    /// Scratch of `do_steps`: the instances whose step of this base step is posted, not finished.
    pub posted: Vec<u32>,
}

/// Where a non-finite value was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Seen {
    /// On a connection or by a recorder at step `k` (every connection is looked
    /// at every base step, whether or not its destination is active): it was
    /// made by the `evaluate` at `k` (feedthrough output) or by the `do_step`
    /// that ended at `k`.
    Leaving,
    /// By the sweep at the end of a run call (an output nobody reads).
    RunEnd,
    /// In the kept-aside outputs of a slow instance whose macro step is not over.
    Pending,
}

/// Step `k` and the time grid `(t0, h)`: where in the run a value is looked at.
#[derive(Debug, Clone, Copy)]
pub(crate) struct At {
    pub k: u64,
    pub t0: f64,
    pub h: f64,
}

/// The [`Error::NonFinite`] of `value` of variable `vr` of instance `i`, found at `at.k`.
#[cold]
#[inline(never)]
pub(crate) fn non_finite(
    insts: &[Instance],
    info: &[InstInfo],
    (i, vr, value): (u32, u32, f64),
    at: At,
    seen: Seen,
) -> Error {
    let inst = &insts[i as usize];
    let var = &inst.spec().vars[vr as usize];
    let m = info[i as usize].rate as u64;
    let (during, step, k_time) = match seen {
        Seen::RunEnd if at.k == 0 => ("initialization", 0, 0), // the check at build: nothing has stepped yet
        Seen::RunEnd => ("the end-of-run check", at.k, at.k),
        Seen::Pending => ("do_step", at.k - at.k % m, at.k - at.k % m + m),
        Seen::Leaving if var.causality == Causality::Output && !var.depends_on.is_empty() => ("evaluate", at.k, at.k),
        Seen::Leaving if at.k >= m => ("do_step", at.k - m, at.k),
        Seen::Leaving => ("initialization", 0, at.k),
    };
    Error::NonFinite {
        instance: inst.name().to_string(),
        kind: inst.kind().to_string(),
        var: var.name.to_string(),
        value,
        time: at.t0 + (k_time as f64) * at.h,
        step,
        during,
    }
}

/// `k` with `t0 + k·h == t` within 1e-9 relative, or an error.
pub(crate) fn grid_step(t: f64, t0: f64, h: f64, what: &'static str) -> Result<u64, Error> {
    if !t.is_finite() {
        return Err(Error::OffGrid { what, t, t0, h });
    }
    if t < t0 {
        return Err(Error::InThePast { what, t, now: t0 });
    }
    let q = ((t - t0) / h).round();
    if q >= crate::MAX_GRID_STEPS as f64 {
        return Err(Error::TooManySteps { what, t, t0, h, steps: q, max: crate::MAX_GRID_STEPS });
    }
    if (q * h - (t - t0)).abs() > 1e-9 * (t - t0).abs().max(h) {
        return Err(Error::OffGrid { what, t, t0, h });
    }
    Ok(q as u64)
}

impl Core {
    #[inline(always)]
    pub(crate) fn time_at(&self, k: u64) -> f64 {
        // k < 9e15 (see `grid_step`): as i64 it converts to the same f64 in one instruction.
        self.t0 + (k as i64 as f64) * self.h
    }

    #[inline(always)]
    pub(crate) fn at(&self, k: u64) -> At {
        At { k, t0: self.t0, h: self.h }
    }
}
