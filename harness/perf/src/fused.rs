//! Hand-fused loops of the IP bench experiment without the master: the floor of the comparison.
//!
//! Every loop computes exactly what the master computes for the description of a
//! [`torsion_experiments::Experiment`] in the two-mass layout with encoder feedback and no
//! load torque (instances `ref` Step, `ctrl` IP/MIP/MIPD with its own limit, `enc` Encoder,
//! `plant` TwoMass; Gauss–Seidel coupling, every block at rate 1), with the same
//! floating-point operations in the same order, so the results are bit-identical (tested
//! against the master). Each loop configures its blocks from the parameters of that
//! description ([`Experiment::desc`]):
//!
//! - [`equations`]: the equations written out by hand in one loop — discrete IP controller
//!   (Tustin, clamping anti-windup, `xd⁺ = xd + Bd·[r, y, c]`, `u = clamp(Cd xd + Dd [r, y])`),
//!   the encoder count `floor(φ ppr/2π)` and count difference, the plant `x⁺ = Ad x + Bd τ`
//!   (4×4 ZOH matrices) — plain locals and arrays, no trait calls, no checks. This is the floor.
//! - [`blocks`]: the library's block structs (`Step`, `Ipd`, `Encoder`, `TwoMass`) called
//!   through their `Block` methods on concrete types (static dispatch, inlinable), with the same
//!   copies as the master but no `dyn`, no finite checks, no schedule.
//! - [`enum_loop`]: the same block structs in a list of instances of an `enum` of the four
//!   kinds, stepped by the generic loop of [`dyn_loop`] (same event list) with `match` dispatch:
//!   static dispatch over the built-in kinds without unrolling the loop over instances.
//! - [`arena_loop`]: [`dyn_loop`] without checks (same event list, `dyn Block` from the
//!   registry) with the value vectors of all blocks back to back in one flat arena and every
//!   copy a precomputed pair of absolute indices.
//!
//! One base step of the master (see `torsion_master`): `do_step(t_k, h)` of every block, then
//! the communication point at `t_{k+1}`: `enc.phi ← plant.phi_m`, evaluate the encoder;
//! `ctrl.r ← ref.y`, `ctrl.y ← enc.w`, evaluate the controller; `plant.tau_m ← ctrl.u`.

use crate::error::Error;
use std::f64::consts::TAU;
use torsion_blocks::control::Ipd;
use torsion_blocks::lti::Method;
use torsion_blocks::plant::TwoMass;
use torsion_blocks::signal::{Encoder, Step};
use torsion_core::Block;
use torsion_design::Controller;
use torsion_experiments::bench::Layout;
use torsion_experiments::Experiment;
use torsion_master::SystemDesc;

/// State after a run: `[w_m, w_l, phi_m, tau]` (rad/s, rad/s, rad, N·m) at the last point.
pub type Final = [f64; 4];

/// Instance names of the description, in its order (the indices of [`schedule`]).
const NAMES: [&str; 4] = ["ref", "ctrl", "enc", "plant"];

/// The description of `e`, checked to be the four-instance loop the fused loops are written for.
fn four_instances(e: &Experiment) -> Result<SystemDesc, Error> {
    let d = e.desc()?;
    let kinds = ["Step", e.controller.kind(), "Encoder", "TwoMass"];
    let shape: Vec<(&str, &str)> = d.instances.iter().map(|i| (i.name.as_str(), i.kind.name())).collect();
    let want: Vec<(&str, &str)> = NAMES.into_iter().zip(kinds).collect();
    if e.layout != Layout::TwoMass || !e.encoder || shape != want {
        return Err(Error::Fused {
            what: format!("the fused loops are written for {want:?} with encoder feedback, got {shape:?}"),
        });
    }
    Ok(d)
}

/// `block` with its start values, the parameters of instance `i` of `d` set by name, configured.
fn configured<B: Block>(mut block: B, d: &SystemDesc, i: usize) -> Result<(B, Vec<f64>), Error> {
    let mut v = block.spec().start_values();
    for (n, x) in d.instances[i].params.pairs() {
        let vr = block.spec().vr(n).ok_or_else(|| Error::Fused { what: format!("{}: no variable '{n}'", NAMES[i]) })?;
        v[vr as usize] = x;
    }
    block.configure(&v)?;
    Ok((block, v))
}

/// Plant ZOH matrices for step `h` as fixed arrays, from the plant's configured values `vp`.
fn plant_zoh(vp: &[f64], h: f64) -> Result<([[f64; 4]; 4], [f64; 4]), Error> {
    let (jm, jl, ks) = (vp[TwoMass::JM], vp[TwoMass::JL], vp[TwoMass::KS]);
    let d = TwoMass::state_space(jm, jl, ks, vp[TwoMass::B], vp[TwoMass::BM], vp[TwoMass::BL])
        .discretize(h, Method::Zoh)?;
    let mut ad = [[0.0; 4]; 4];
    let mut bd = [0.0; 4];
    for (i, row) in ad.iter_mut().enumerate() {
        for (j, a) in row.iter_mut().enumerate() {
            *a = d.ad[(i, j)];
        }
        bd[i] = d.bd[(i, 0)];
    }
    Ok((ad, bd))
}

/// Encoder count `floor(φ ppr/2π)` with the edge snap of `torsion_blocks::signal::encoder`.
#[inline(always)]
fn count(phi: f64, ppr: f64) -> f64 {
    let x = phi * ppr / TAU;
    let r = x.round();
    if (x - r).abs() <= 1e-9 * x.abs().max(1.0) { r } else { x }.floor()
}

/// The IP bench experiment as one hand-written loop of its equations (module docs); `steps`
/// base steps. IP only (one controller state).
pub fn equations(e: &Experiment, steps: u64) -> Result<Final, Error> {
    if e.controller != Controller::Ip {
        return Err(Error::Fused { what: "the hand-fused equations are written for the IP controller".into() });
    }
    let d = four_instances(e)?;
    let (src, _) = configured(Step::new(), &d, 0)?;
    let (c, vc) = configured(Ipd::new(Controller::Ip), &d, 1)?;
    let (_, ve) = configured(Encoder::new(), &d, 2)?;
    let (_, vp) = configured(TwoMass::new(), &d, 3)?;
    let h = d.base_step;
    let (ad, bd) = plant_zoh(&vp, h)?;
    let m = *c.mats();
    let (cad, cb0, cb1, cb2, cc, cd0, cd1, bi0, bi1) =
        (m.ad[0][0], m.bd[0][0], m.bd[0][1], m.bd[0][2], m.cd[0], m.dd[0], m.dd[1], m.b_int[0], m.b_int[1]);
    let (lo, hi) = (vc[Ipd::U_MIN], vc[Ipd::U_MAX]);
    let (ppr, ts) = (ve[Encoder::PPR], ve[Encoder::TS]);
    let clamp = |u: f64| {
        if u > hi {
            hi
        } else if u < lo {
            lo
        } else {
            u
        }
    };
    // t0 = 0: plant at rest, encoder count 0, controller state 0 (integral term i0 = 0 with the
    // start inputs r = y = 0); the communication point at t0 gives r = step(0), w = 0.
    let mut x = [0.0f64; 4];
    let mut xc = 0.0f64;
    let mut cnt = count(0.0, ppr);
    let mut prev = cnt;
    let mut r = src.value(0.0);
    let mut w = (cnt - prev) * TAU / (ppr * ts);
    let mut tau = clamp(cd0 * r + cd1 * w + cc * xc);
    for k in 0..steps {
        let t = (k as f64) * h;
        // controller: advance with the clamping correction decided at t_k
        let uu = cd0 * r + cd1 * w + cc * xc;
        let drive = bi0 * r + bi1 * w;
        let cw = if (uu > hi && drive > 0.0) || (uu < lo && drive < 0.0) { -drive } else { 0.0 };
        xc = cb0 * r + cb1 * w + cb2 * cw + cad * xc;
        // encoder: commit the count at t_k
        prev = cnt;
        // plant: exact ZOH step with tau held
        let mut y = [0.0; 4];
        for (i, yi) in y.iter_mut().enumerate() {
            let mut s = bd[i] * tau;
            for j in 0..4 {
                s += ad[i][j] * x[j];
            }
            *yi = s;
        }
        x = y;
        r = src.value(t + h);
        // communication point at t_{k+1}
        cnt = count(x[0], ppr);
        w = (cnt - prev) * TAU / (ppr * ts);
        tau = clamp(cd0 * r + cd1 * w + cc * xc);
    }
    Ok([x[2], x[3], x[0], tau])
}

/// Value vectors of `ref`, `ctrl`, `enc`, `plant`.
type Values<'a> = (&'a [f64], &'a mut [f64], &'a mut [f64], &'a mut [f64]);

/// An evaluate event: the instance and its copies `(src instance, src vr, dst vr)`.
type Event = (usize, Vec<(usize, usize, usize)>);

/// The late copy after the events: `(src instance, src vr, dst instance, dst vr)`.
type Late = (usize, usize, usize, usize);

/// The master's communication point of the experiment resolved to indices, for the instances
/// `ref, ctrl, enc, plant` (0..4, [`NAMES`]) and `vr(instance, name)`: the evaluate events in
/// order, then the late copy `plant.tau_m ← ctrl.u`.
fn schedule(vr: impl Fn(usize, &str) -> Result<usize, Error>) -> Result<(Vec<Event>, Late), Error> {
    let events: Vec<Event> = vec![
        (2, vec![(3, vr(3, "phi_m")?, vr(2, "phi")?)]),
        (1, vec![(0, vr(0, "y")?, vr(1, "r")?), (2, vr(2, "w")?, vr(1, "y")?)]),
    ];
    Ok((events, (1, vr(1, "u")?, 3, vr(3, "tau_m")?)))
}

/// The four configured and initialized block structs of the experiment with their value vectors.
type Library = ((Step, Vec<f64>), (Ipd, Vec<f64>), (Encoder, Vec<f64>), (TwoMass, Vec<f64>));

fn library_blocks(e: &Experiment) -> Result<Library, Error> {
    let d = four_instances(e)?;
    let (mut src, mut vr) = configured(Step::new(), &d, 0)?;
    let (mut ctrl, mut vc) = configured(Ipd::new(e.controller), &d, 1)?;
    let (mut enc, mut ve) = configured(Encoder::new(), &d, 2)?;
    let (mut plant, mut vp) = configured(TwoMass::new(), &d, 3)?;
    src.initialize(0.0, &mut vr)?;
    ctrl.initialize(0.0, &mut vc)?;
    enc.initialize(0.0, &mut ve)?;
    plant.initialize(0.0, &mut vp)?;
    Ok(((src, vr), (ctrl, vc), (enc, ve), (plant, vp)))
}

/// The bench experiment (any of the three controllers) through the library's block structs
/// with static dispatch and the master's copies (module docs); `steps` base steps.
pub fn blocks(e: &Experiment, steps: u64) -> Result<Final, Error> {
    let ((mut src, mut vr), (mut ctrl, mut vc), (mut enc, mut ve), (mut plant, mut vp)) = library_blocks(e)?;
    let h = e.h();
    #[inline(always)]
    fn comm(
        t: f64,
        (ctrl, enc): (&mut Ipd, &mut Encoder),
        (vr, vc, ve, vp): Values<'_>,
    ) -> Result<(), torsion_core::BlockError> {
        ve[Encoder::PHI] = vp[TwoMass::PHI_M];
        enc.evaluate(t, ve)?;
        vc[Ipd::R] = vr[Step::Y];
        vc[Ipd::Y] = ve[Encoder::W];
        ctrl.evaluate(t, vc)?;
        vp[TwoMass::TAU_M] = vc[Ipd::U];
        Ok(())
    }
    comm(0.0, (&mut ctrl, &mut enc), (&vr, &mut vc, &mut ve, &mut vp))?;
    for k in 0..steps {
        let t = (k as f64) * h;
        src.do_step(t, h, &mut vr)?;
        ctrl.do_step(t, h, &mut vc)?;
        enc.do_step(t, h, &mut ve)?;
        plant.do_step(t, h, &mut vp)?;
        let t1 = ((k + 1) as f64) * h;
        comm(t1, (&mut ctrl, &mut enc), (&vr, &mut vc, &mut ve, &mut vp))?;
    }
    Ok([vp[TwoMass::W_M], vp[TwoMass::W_L], vp[TwoMass::PHI_M], vp[TwoMass::TAU_M]])
}

/// The same experiment through the master (no observers): [`Experiment::desc`] built; `steps`
/// base steps.
pub fn master(e: &Experiment, steps: u64) -> Result<Final, Error> {
    let mut sys = e.desc()?.build()?;
    sys.run_steps(steps)?;
    Ok([sys.get("plant.w_m")?, sys.get("plant.w_l")?, sys.get("plant.phi_m")?, sys.get("plant.tau_m")?])
}

/// A minimal generic loop over the four registry instances of the description (`dyn Block`
/// through [`torsion_core::Instance::parts`]), with the master's evaluation order and copies
/// resolved to indices, rate 1 only, no schedule or observers; with `check`, a finite check of
/// every output and local after each `do_step` and of every feedthrough output after each
/// `evaluate` (where the master checks only the values that leave an instance). It splits the
/// cost into dispatch, copies and checks (docs/performance.md); not a replacement of the master.
pub fn dyn_loop(e: &Experiment, steps: u64, check: bool) -> Result<Final, Error> {
    use torsion_core::{Causality, Instance};
    let d = four_instances(e)?;
    let mut insts: Vec<Instance> = (0..NAMES.len()).map(|i| d.instantiate(i)).collect::<Result<_, _>>()?;
    for i in &mut insts {
        i.initialize(0.0)?;
    }
    let (events, late) = schedule(|i, n| Ok(insts[i].vr(n)? as usize))?;
    let checked = |i: &Instance, ev: bool| -> Vec<usize> {
        let s = i.spec();
        (0..s.vars.len())
            .filter(|&j| {
                let v = &s.vars[j];
                if ev {
                    v.causality == Causality::Local || !v.depends_on.is_empty()
                } else {
                    matches!(v.causality, Causality::Output | Causality::Local)
                }
            })
            .collect()
    };
    let chk_step: Vec<Vec<usize>> = insts.iter().map(|i| checked(i, false)).collect();
    let chk_ev: Vec<Vec<usize>> = insts.iter().map(|i| checked(i, true)).collect();
    let finite = |v: &[f64], idx: &[usize]| idx.iter().all(|&j| v[j].is_finite());
    let nonfinite = || Error::Fused { what: "non-finite value in dyn_loop".into() };
    let comm = |insts: &mut Vec<Instance>, t: f64| -> Result<(), Error> {
        for (i, copies) in &events {
            for &(s, sv, dv) in copies {
                let x = insts[s].values()[sv];
                insts[*i].parts().1[dv] = x;
            }
            let (b, v) = insts[*i].parts();
            b.evaluate(t, v)?;
            if check && !finite(v, &chk_ev[*i]) {
                return Err(nonfinite());
            }
        }
        let x = insts[late.0].values()[late.1];
        insts[late.2].parts().1[late.3] = x;
        Ok(())
    };
    comm(&mut insts, 0.0)?;
    let h = d.base_step;
    for k in 0..steps {
        let t = (k as f64) * h;
        for (i, inst) in insts.iter_mut().enumerate() {
            let (b, v) = inst.parts();
            b.do_step(t, h, v)?;
            if check && !finite(v, &chk_step[i]) {
                return Err(nonfinite());
            }
        }
        comm(&mut insts, ((k + 1) as f64) * h)?;
    }
    let v = insts[3].values();
    Ok([v[TwoMass::W_M], v[TwoMass::W_L], v[TwoMass::PHI_M], v[TwoMass::TAU_M]])
}

/// One of the library's block kinds of the experiment, dispatched by `match` ([`enum_loop`]).
enum Kind {
    Step(Step),
    Ctrl(Ipd),
    Enc(Encoder),
    Plant(TwoMass),
}

impl Kind {
    fn block(&self) -> &dyn Block {
        match self {
            Kind::Step(b) => b,
            Kind::Ctrl(b) => b,
            Kind::Enc(b) => b,
            Kind::Plant(b) => b,
        }
    }

    #[inline(always)]
    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), torsion_core::BlockError> {
        match self {
            Kind::Step(b) => b.do_step(t, h, v),
            Kind::Ctrl(b) => b.do_step(t, h, v),
            Kind::Enc(b) => b.do_step(t, h, v),
            Kind::Plant(b) => b.do_step(t, h, v),
        }
    }

    #[inline(always)]
    fn evaluate(&mut self, t: f64, v: &mut [f64]) -> Result<(), torsion_core::BlockError> {
        match self {
            Kind::Step(b) => b.evaluate(t, v),
            Kind::Ctrl(b) => b.evaluate(t, v),
            Kind::Enc(b) => b.evaluate(t, v),
            Kind::Plant(b) => b.evaluate(t, v),
        }
    }
}

/// [`dyn_loop`] without checks, with the instances a list of `(Kind, values)` instead of
/// `Box<dyn Block>`: the same generic loop and event list, `match` dispatch over the built-in
/// kinds (each arm inlinable). Measures what static dispatch alone saves (docs/performance.md).
pub fn enum_loop(e: &Experiment, steps: u64) -> Result<Final, Error> {
    let (src, ctrl, enc, plant) = library_blocks(e)?;
    let mut insts: Vec<(Kind, Vec<f64>)> = vec![
        (Kind::Step(src.0), src.1),
        (Kind::Ctrl(ctrl.0), ctrl.1),
        (Kind::Enc(enc.0), enc.1),
        (Kind::Plant(plant.0), plant.1),
    ];
    let (events, late) = schedule(|i, n| {
        let b = insts[i].0.block();
        b.spec().vr(n).map(|v| v as usize).ok_or_else(|| Error::Fused { what: format!("no variable '{n}'") })
    })?;
    let comm = |insts: &mut Vec<(Kind, Vec<f64>)>, t: f64| {
        for (i, copies) in &events {
            for &(s, sv, dv) in copies {
                let x = insts[s].1[sv];
                insts[*i].1[dv] = x;
            }
            let (b, v) = &mut insts[*i];
            b.evaluate(t, v)?;
        }
        let x = insts[late.0].1[late.1];
        insts[late.2].1[late.3] = x;
        Ok::<(), torsion_core::BlockError>(())
    };
    comm(&mut insts, 0.0)?;
    let h = e.h();
    for k in 0..steps {
        let t = (k as f64) * h;
        for (b, v) in insts.iter_mut() {
            b.do_step(t, h, v)?;
        }
        comm(&mut insts, ((k + 1) as f64) * h)?;
    }
    let v = &insts[3].1;
    Ok([v[TwoMass::W_M], v[TwoMass::W_L], v[TwoMass::PHI_M], v[TwoMass::TAU_M]])
}

/// The four registry blocks of the description (no [`torsion_core::Instance`]) with their value
/// vectors back to back in one arena: `(blocks, arena, ranges)`, block `i` owning
/// `arena[ranges[i].0..ranges[i].1]`. Each block is created by `torsion_blocks::create`, its
/// parameters set by name, then configured, initialized and evaluated at `t0 = 0` (what
/// `Instance::initialize` does, without the phase machine and range checks).
type Arena = (Vec<Box<dyn Block>>, Vec<f64>, Vec<(usize, usize)>);

fn arena_blocks(e: &Experiment) -> Result<Arena, Error> {
    let d = four_instances(e)?;
    let (mut blocks, mut arena, mut ranges) = (Vec::new(), Vec::new(), Vec::new());
    for inst in &d.instances {
        let name = &inst.name;
        let mut b = torsion_blocks::create(inst.kind.name(), &inst.args)?;
        let mut v = b.spec().start_values();
        for (n, x) in inst.params.pairs() {
            let vr = b.spec().vr(n).ok_or_else(|| Error::Fused { what: format!("{name}: no variable '{n}'") })?;
            v[vr as usize] = x;
        }
        b.configure(&v)?;
        b.initialize(0.0, &mut v)?;
        b.evaluate(0.0, &mut v)?;
        ranges.push((arena.len(), arena.len() + v.len()));
        arena.extend_from_slice(&v);
        blocks.push(b);
    }
    Ok((blocks, arena, ranges))
}

/// [`schedule`] resolved to absolute arena indices: per event `(block, its range, copies
/// (src, dst))`, and the late copy `(src, dst)`.
type ArenaEvent = (usize, (usize, usize), Vec<(usize, usize)>);

fn arena_schedule(
    blocks: &[Box<dyn Block>],
    ranges: &[(usize, usize)],
) -> Result<(Vec<ArenaEvent>, (usize, usize)), Error> {
    let (events, late) = schedule(|i, n| {
        blocks[i].spec().vr(n).map(|v| v as usize).ok_or_else(|| Error::Fused { what: format!("no variable '{n}'") })
    })?;
    let abs = |i: usize, vr: usize| ranges[i].0 + vr;
    let events = events
        .into_iter()
        .map(|(i, copies)| (i, ranges[i], copies.into_iter().map(|(s, sv, dv)| (abs(s, sv), abs(i, dv))).collect()))
        .collect();
    Ok((events, (abs(late.0, late.1), abs(late.2, late.3))))
}

/// The plant's final values from the arena.
fn arena_final(arena: &[f64], ranges: &[(usize, usize)]) -> Final {
    let v = &arena[ranges[3].0..ranges[3].1];
    [v[TwoMass::W_M], v[TwoMass::W_L], v[TwoMass::PHI_M], v[TwoMass::TAU_M]]
}

/// [`dyn_loop`] without checks over one flat value arena (module docs): the same registry
/// blocks behind `dyn Block`, the same event list, but every copy `arena[dst] = arena[src]`
/// with precomputed absolute indices and every call on `&mut arena[lo..hi]`. Measures what two
/// levels of `Vec` (instances, then their values) cost the generic loop (docs/performance.md).
pub fn arena_loop(e: &Experiment, steps: u64) -> Result<Final, Error> {
    let (mut blocks, mut arena, ranges) = arena_blocks(e)?;
    let (events, late) = arena_schedule(&blocks, &ranges)?;
    let comm = |blocks: &mut [Box<dyn Block>], arena: &mut [f64], t: f64| {
        for (i, (lo, hi), copies) in &events {
            for &(s, d) in copies {
                arena[d] = arena[s];
            }
            blocks[*i].evaluate(t, &mut arena[*lo..*hi])?;
        }
        arena[late.1] = arena[late.0];
        Ok::<(), torsion_core::BlockError>(())
    };
    comm(&mut blocks, &mut arena, 0.0)?;
    let h = e.h();
    for k in 0..steps {
        let t = (k as f64) * h;
        for (b, &(lo, hi)) in blocks.iter_mut().zip(&ranges) {
            b.do_step(t, h, &mut arena[lo..hi])?;
        }
        comm(&mut blocks, &mut arena, ((k + 1) as f64) * h)?;
    }
    Ok(arena_final(&arena, &ranges))
}
