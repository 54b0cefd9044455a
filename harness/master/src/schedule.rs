//! Build-time analysis: the Gauss–Seidel evaluation schedule and algebraic-loop detection.
//!
//! The analysis works at *variable* level. Nodes are the direct-feedthrough
//! outputs (`depends_on` non-empty); output `y` of instance `j` depends on
//! output `x` of instance `i` when `y` depends directly on an input `u` of `j`
//! and a connection goes `i.x → j.u`. State-only outputs are final at the start
//! of a communication point (they were written by the previous `do_step`).
//!
//! The schedule is a sequence of *events* `(instance, copies)`: copy the listed
//! connections into the instance, then call its `evaluate`. It is produced by a
//! stable Kahn-style sweep:
//! 1. pick the first instance (insertion order) all of whose pending
//!    feedthrough outputs have all their inputs final — the usual case, which
//!    yields a stable topological order with one event per instance;
//! 2. otherwise pick the first instance that can finalize at least one pending
//!    output (a block with independent paths that sits on an instance-level
//!    cycle which is not a variable-level one is evaluated twice; `evaluate` is
//!    idempotent, so this is exact);
//! 3. otherwise the pending outputs form a variable-level cycle: an algebraic loop.
//!
//! Connections not copied by any event (their destination input feeds no
//! output through, or its source is evaluated later) are copied after the
//! evaluate pass ("late copies"), before observers and `do_step`.

use crate::error::Error;
use std::cell::Cell;
use torsion_core::{Causality, Instance};

/// One connection, resolved to indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Conn {
    pub src: u32,
    pub src_vr: u32,
    pub dst: u32,
    pub dst_vr: u32,
}

/// A copy into the instance of an [`Event`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CopyIn {
    pub src: u32,
    pub src_vr: u32,
    pub dst_vr: u32,
}

/// Copy `copies` into `inst`, then evaluate it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Event {
    pub inst: u32,
    pub copies: (u32, u32),
}

/// One operation of the Gauss–Seidel communication point: the schedule
/// flattened at build (events with their copies, then the late copies), so the
/// step loop walks one array. Both act only when the destination is active.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Op {
    /// Transfer a connection into an instance of step multiple `rate`.
    Copy { c: Conn, rate: u32 },
    /// Evaluate an instance of step multiple `rate`.
    Eval { inst: u32, rate: u32 },
}

impl Schedule {
    /// The flat operation list; `rates[i]` is the step multiple of instance `i`.
    pub(crate) fn ops(&self, rates: &[u32]) -> Vec<Op> {
        let mut ops = Vec::new();
        for ev in &self.events {
            let rate = rates[ev.inst as usize];
            for cp in &self.copies[ev.copies.0 as usize..ev.copies.1 as usize] {
                let c = Conn { src: cp.src, src_vr: cp.src_vr, dst: ev.inst, dst_vr: cp.dst_vr };
                ops.push(Op::Copy { c, rate });
            }
            ops.push(Op::Eval { inst: ev.inst, rate });
        }
        ops.extend(self.late.iter().map(|&c| Op::Copy { c, rate: rates[c.dst as usize] }));
        ops
    }
}

pub(crate) struct Schedule {
    pub events: Vec<Event>,
    pub copies: Vec<CopyIn>,
    pub late: Vec<Conn>,
}

/// Feedthrough outputs of an instance: (output vr, input vrs it depends on).
fn ft_outputs(inst: &Instance) -> Vec<(u32, Vec<u32>)> {
    inst.spec()
        .vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output && !v.depends_on.is_empty())
        .map(|(i, v)| (i as u32, v.depends_on.clone()))
        .collect()
}

/// Where an instance stands in the sweep (module doc): it has pending feedthrough outputs;
/// all of them can be finalized now (rule 1); at least one can (rule 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct Status {
    pending: bool,
    full: bool,
    partial: bool,
}

/// Every instance's [`Status`], and the instances that rules 1 and 2 may pick, in order.
struct Candidates {
    state: Vec<Status>,
    full: std::collections::BTreeSet<usize>,
    partial: std::collections::BTreeSet<usize>,
    /// Instances with pending outputs.
    pending: usize,
}

impl Candidates {
    fn set(&mut self, i: usize, new: Status) {
        let old = std::mem::replace(&mut self.state[i], new);
        self.pending = self.pending + usize::from(new.pending) - usize::from(old.pending);
        for (set, was, is) in [(&mut self.full, old.full, new.full), (&mut self.partial, old.partial, new.partial)] {
            if was && !is {
                set.remove(&i);
            } else if is && !was {
                set.insert(i);
            }
        }
    }
    /// Rule 1, else rule 2 (module doc); `None`: an algebraic loop.
    fn pick(&self) -> Option<usize> {
        self.full.first().or_else(|| self.partial.first()).copied()
    }
}

/// The Gauss–Seidel schedule, or [`Error::AlgebraicLoop`].
///
/// The sweep of the module doc, kept incremental: each instance's [`Status`] is recomputed
/// only when one of its own outputs or an output feeding one of its inputs becomes final, and
/// the candidates of rules 1 and 2 are kept in ordered sets — O((n + c + d)·log n) for `n`
/// instances, `c` connections and `d` feedthrough dependencies, the same events in the same
/// order as rescanning every instance before each event (tests: `tests::scale`).
pub(crate) fn gauss_seidel(insts: &[Instance], conns: &[Conn]) -> Result<Schedule, Error> {
    gauss_seidel_counted(insts, conns, &Cell::new(0))
}

/// [`gauss_seidel`], adding to `work` one per variable, connection, dependency and candidate
/// it visits (what its running time is proportional to, up to the ordered sets' `log n`).
pub(crate) fn gauss_seidel_counted(insts: &[Instance], conns: &[Conn], work: &Cell<u64>) -> Result<Schedule, Error> {
    use std::collections::{BTreeSet, HashMap};
    let tick = |n: usize| work.set(work.get() + n as u64);
    let n = insts.len();
    let ft: Vec<Vec<(u32, Vec<u32>)>> = insts.iter().map(ft_outputs).collect();
    let mut driver: Vec<Vec<Option<usize>>> = insts.iter().map(|i| vec![None; i.spec().vars.len()]).collect();
    for (c, conn) in conns.iter().enumerate() {
        driver[conn.dst as usize][conn.dst_vr as usize] = Some(c);
    }
    // fin[i][vr]: the value is final at this communication point.
    let mut fin: Vec<Vec<bool>> = insts.iter().map(|i| vec![true; i.spec().vars.len()]).collect();
    for (i, outs) in ft.iter().enumerate() {
        tick(fin[i].len() + outs.len());
        for (y, _) in outs {
            fin[i][*y as usize] = false;
        }
    }
    tick(conns.len());
    // the connections into each instance (in connection order), and out of each feedthrough output
    let mut into: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut out_of: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (c, conn) in conns.iter().enumerate() {
        into[conn.dst as usize].push(c);
        if !fin[conn.src as usize][conn.src_vr as usize] {
            out_of.entry((conn.src, conn.src_vr)).or_default().push(c);
        }
    }
    let mut copied = vec![false; conns.len()];
    let mut events = Vec::new();
    let mut copies = Vec::new();

    let ready = |fin: &Vec<Vec<bool>>, i: usize, u: u32| match driver[i][u as usize] {
        None => true,
        Some(c) => fin[conns[c].src as usize][conns[c].src_vr as usize],
    };
    let can = |fin: &Vec<Vec<bool>>, i: usize, deps: &[u32]| deps.iter().all(|&u| ready(fin, i, u));
    let status = |fin: &Vec<Vec<bool>>, i: usize| {
        let mut st = Status { pending: false, full: true, partial: false };
        tick(ft[i].len());
        for (_, d) in ft[i].iter().filter(|(y, _)| !fin[i][*y as usize]) {
            tick(d.len());
            st.pending = true;
            if can(fin, i, d) {
                st.partial = true;
            } else {
                st.full = false;
            }
        }
        st.full &= st.pending;
        st
    };
    let mut sweep =
        Candidates { state: vec![Status::default(); n], full: BTreeSet::new(), partial: BTreeSet::new(), pending: 0 };
    for i in 0..n {
        sweep.set(i, status(&fin, i));
    }
    let mut affected: Vec<usize> = Vec::new();
    while sweep.pending > 0 {
        let Some(i) = sweep.pick() else {
            return Err(loop_error(insts, conns, &ft, &driver, &fin));
        };
        let start = copies.len() as u32;
        tick(into[i].len());
        for &c in &into[i] {
            let conn = conns[c];
            if !copied[c] && fin[conn.src as usize][conn.src_vr as usize] {
                copied[c] = true;
                copies.push(CopyIn { src: conn.src, src_vr: conn.src_vr, dst_vr: conn.dst_vr });
            }
        }
        // Decide what this evaluate finalizes from the state before it (a
        // self-connection i.y -> i.u is not copied within the same event).
        let now: Vec<u32> =
            ft[i].iter().filter(|(y, d)| !fin[i][*y as usize] && can(&fin, i, d)).map(|(y, _)| *y).collect();
        affected.clear();
        affected.push(i);
        for y in now {
            fin[i][y as usize] = true;
            if let Some(cs) = out_of.get(&(i as u32, y)) {
                affected.extend(cs.iter().map(|&c| conns[c].dst as usize));
            }
        }
        affected.sort_unstable();
        affected.dedup();
        tick(affected.len());
        for &a in &affected {
            sweep.set(a, status(&fin, a));
        }
        events.push(Event { inst: i as u32, copies: (start, copies.len() as u32) });
    }
    let late = conns.iter().zip(&copied).filter(|(_, &c)| !c).map(|(c, _)| *c).collect();
    Ok(Schedule { events, copies, late })
}

/// The sweep of the module doc done literally (every instance rescanned before each event):
/// the reference [`gauss_seidel`] is checked against.
#[cfg(test)]
pub(crate) fn gauss_seidel_rescan(insts: &[Instance], conns: &[Conn]) -> Result<Schedule, Error> {
    let n = insts.len();
    let ft: Vec<Vec<(u32, Vec<u32>)>> = insts.iter().map(ft_outputs).collect();
    let mut driver: Vec<Vec<Option<usize>>> = insts.iter().map(|i| vec![None; i.spec().vars.len()]).collect();
    for (c, conn) in conns.iter().enumerate() {
        driver[conn.dst as usize][conn.dst_vr as usize] = Some(c);
    }
    // fin[i][vr]: the value is final at this communication point.
    let mut fin: Vec<Vec<bool>> = insts.iter().map(|i| vec![true; i.spec().vars.len()]).collect();
    for (i, outs) in ft.iter().enumerate() {
        for (y, _) in outs {
            fin[i][*y as usize] = false;
        }
    }
    let mut copied = vec![false; conns.len()];
    let mut events = Vec::new();
    let mut copies = Vec::new();

    let ready = |fin: &Vec<Vec<bool>>, i: usize, u: u32| match driver[i][u as usize] {
        None => true,
        Some(c) => fin[conns[c].src as usize][conns[c].src_vr as usize],
    };
    loop {
        let pending = |fin: &Vec<Vec<bool>>, i: usize| ft[i].iter().any(|(y, _)| !fin[i][*y as usize]);
        if !(0..n).any(|i| pending(&fin, i)) {
            break;
        }
        let can = |fin: &Vec<Vec<bool>>, i: usize, deps: &[u32]| deps.iter().all(|&u| ready(fin, i, u));
        let full = (0..n).find(|&i| {
            pending(&fin, i) && ft[i].iter().filter(|(y, _)| !fin[i][*y as usize]).all(|(_, d)| can(&fin, i, d))
        });
        let pick =
            full.or_else(|| (0..n).find(|&i| ft[i].iter().any(|(y, d)| !fin[i][*y as usize] && can(&fin, i, d))));
        let Some(i) = pick else {
            return Err(loop_error(insts, conns, &ft, &driver, &fin));
        };
        let start = copies.len() as u32;
        for (c, conn) in conns.iter().enumerate() {
            if conn.dst as usize == i && !copied[c] && fin[conn.src as usize][conn.src_vr as usize] {
                copied[c] = true;
                copies.push(CopyIn { src: conn.src, src_vr: conn.src_vr, dst_vr: conn.dst_vr });
            }
        }
        // Decide what this evaluate finalizes from the state before it (a
        // self-connection i.y -> i.u is not copied within the same event).
        let now: Vec<u32> =
            ft[i].iter().filter(|(y, d)| !fin[i][*y as usize] && can(&fin, i, d)).map(|(y, _)| *y).collect();
        for y in now {
            fin[i][y as usize] = true;
        }
        events.push(Event { inst: i as u32, copies: (start, copies.len() as u32) });
    }
    let late = conns.iter().zip(&copied).filter(|(_, &c)| !c).map(|(c, _)| *c).collect();
    Ok(Schedule { events, copies, late })
}

/// Find a variable-level cycle among the pending outputs and describe it.
fn loop_error(
    insts: &[Instance],
    conns: &[Conn],
    ft: &[Vec<(u32, Vec<u32>)>],
    driver: &[Vec<Option<usize>>],
    fin: &[Vec<bool>],
) -> Error {
    // Every pending output has an input driven by another pending output
    // (otherwise it could be finalized); following those drivers must cycle.
    let pred = |(i, y): (usize, u32)| -> Option<((usize, u32), u32)> {
        let deps = &ft[i].iter().find(|(o, _)| *o == y)?.1;
        deps.iter().find_map(|&u| {
            let c = &conns[driver[i][u as usize]?];
            (!fin[c.src as usize][c.src_vr as usize]).then_some(((c.src as usize, c.src_vr), u))
        })
    };
    let start = ft
        .iter()
        .enumerate()
        .find_map(|(i, outs)| outs.iter().find(|(y, _)| !fin[i][*y as usize]).map(|(y, _)| (i, *y)));
    let Some(mut node) = start else {
        return Error::AlgebraicLoop { instances: vec![], path: "unresolved dependencies".into() };
    };
    // walk[j] is fed by walk[j + 1] through input via[j] of walk[j].
    let mut walk: Vec<(usize, u32)> = Vec::new();
    let mut via: Vec<u32> = Vec::new();
    let first_repeat = loop {
        if let Some(p) = walk.iter().position(|&w| w == node) {
            break p;
        }
        walk.push(node);
        match pred(node) {
            Some((next, u)) => {
                via.push(u);
                node = next;
            }
            None => {
                return Error::AlgebraicLoop { instances: vec![], path: "unresolved dependencies".into() };
            }
        }
    };
    // The cycle in feeding order: reverse of walk[first_repeat..].
    let mut cyc: Vec<((usize, u32), u32)> =
        walk[first_repeat..].iter().copied().zip(via[first_repeat..].iter().copied()).collect();
    cyc.reverse();
    // cyc[j] = (output node, the input of that node's instance fed by cyc[j-1]).
    let len = cyc.len();
    let rot = (0..len).min_by_key(|&j| (cyc[j].0 .0, cyc[j].0 .1)).unwrap_or(0);
    cyc.rotate_left(rot);
    let name = |i: usize| insts[i].name().to_string();
    let var = |i: usize, vr: u32| insts[i].spec().vars[vr as usize].name.to_string();
    let mut instances: Vec<String> = Vec::new();
    for ((i, _), _) in &cyc {
        if instances.last() != Some(&name(*i)) {
            instances.push(name(*i));
        }
    }
    if instances.len() > 1 && instances.first() == instances.last() {
        instances.pop();
    }
    let mut path = Vec::new();
    for j in 0..len {
        let ((i, y), _) = cyc[j];
        let ((ni, _), nu) = cyc[(j + 1) % len];
        path.push(format!("{}.{} -> {}.{}", name(i), var(i, y), name(ni), var(ni, nu)));
    }
    Error::AlgebraicLoop { instances, path: path.join(", ") }
}

/// Greatest common divisor (for the Jacobi transfer period `lcm(m_src, m_dst)`).
pub(crate) fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}
