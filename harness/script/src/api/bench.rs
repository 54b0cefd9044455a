//! `bench(m, n [, shaft_mm])` and `bench_system(b, controller, gains [, opts])`: the torsion test
//! bench of 000 Sec. IV ([`torsion_blocks::plant::bench`]) as a closed-loop [`System`].
//!
//! # Layouts (all quantities referred to the motor side)
//! The bench mechanics are [`torsion_experiments::bench::bench_wiring`] (the blocks, parameters and
//! wiring of `add_bench`) replayed into the description, so that every run instantiates them
//! afresh; the instances are named `plant` or `rotor`, `gear`, `drive`, `shaft`, `load` as
//! documented in `docs/scripting.md`.
//!
//! Two-mass (default): `ref (Step) → ctrl (IP/MIP/MIPD) → plant (TwoMass, exact ZOH)`, the motor
//! angle through `enc` (Encoder, 8000 ppr, count difference at `Ts`) back to `ctrl.y`. Every block
//! is either sampled at `Ts` or exact for inputs held over a step, so the default base step is `Ts`.
//!
//! Split (with `backlash > 0` or `split: true`), as on the bench (the gear between the rotor and
//! the drive-side inertia), `Layout::Split(Mesh::suggested(p, alpha))`:
//! `rotor (Inertia Jm0) — gear (Backlash α, Km, cm, pd) — drive (Inertia j_drive) —
//! shaft (Shaft ks) — load (Inertia jl)`, with the suggested mesh `Km = 100 ks`, `cm = 2·0.1·ω_g·J_g`
//! ([`torsion_blocks::plant::bench::SplitLayout`]). The inertias integrate with the mesh and shaft
//! torques held over a base step, so the default base step is `Ts/10` (`ω_g h ≈ 0.035`).
//!
//! The controller's own output limit `±limit` (with its anti-windup) is the torque limit:
//! `tau_cmd = ctrl.u_unsat`, `tau = ctrl.u` (applied torque).

use super::design::Gains;
use super::system::System;
use super::{check_options, err, int, opt_bool, opt_num, type_of, Res};
use rhai::{CustomType, Dynamic, Engine, Map, TypeBuilder};
use torsion_blocks::plant::bench::{BenchParams, SplitLayout};
use torsion_design::Controller;
use torsion_experiments::bench::{Layout, Mesh};
use torsion_experiments::Experiment;

/// The script's `Bench`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bench {
    /// The bench parameters (000 Tables II–III), motor side.
    pub p: BenchParams,
    /// The split layout derived from `p` (inertias, suggested mesh).
    pub s: SplitLayout,
}

impl Bench {
    /// `bench(m, n, shaft)`: [`BenchParams::new`] (load configuration `m`, `n`, shaft
    /// diameter in mm); its error as a script error.
    pub fn new(m: i64, n: i64, shaft: i64) -> Res<Self> {
        let p = BenchParams::new(m, n, shaft).or_else(|e| err(format!("bench({m}, {n}, {shaft}): {e}")))?;
        Ok(Bench { p, s: p.split_layout() })
    }
}

impl CustomType for Bench {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("Bench")
            .with_get("m", |b: &mut Bench| b.p.m)
            .with_get("n", |b: &mut Bench| b.p.n)
            .with_get("shaft_mm", |b: &mut Bench| b.p.shaft_mm)
            .with_get("jm", |b: &mut Bench| b.p.jm)
            .with_get("jl", |b: &mut Bench| b.p.jl)
            .with_get("ks", |b: &mut Bench| b.p.ks)
            .with_get("q", |b: &mut Bench| b.p.q)
            .with_get("wa", |b: &mut Bench| b.p.wa)
            .with_get("wr", |b: &mut Bench| b.p.wr)
            .with_get("jm0", |b: &mut Bench| b.p.jm0)
            .with_get("j_drive", |b: &mut Bench| b.p.j_drive)
            .with_get("ng", |b: &mut Bench| b.p.ng)
            .with_get("torque_limit", |b: &mut Bench| b.p.torque_limit)
            .with_get("ppr", |b: &mut Bench| b.p.ppr as i64)
            .with_get("ts", |b: &mut Bench| b.p.ts)
            .with_get("speed_quantum", |b: &mut Bench| b.p.speed_quantum())
            .with_get("km", |b: &mut Bench| b.s.km)
            .with_get("cm", |b: &mut Bench| b.s.cm)
            .with_get("w_mesh", |b: &mut Bench| b.s.w_mesh);
    }
}

const OPTIONS: &[&str] =
    &["step", "t_step", "h", "limit", "encoder", "backlash", "split", "method", "load_torque", "t_load"];

/// Physical gains from a `Gains` object (must be physical) or a map `#{ kp, ki, kd, td }`.
fn physical_gains(g: &Dynamic) -> Res<Gains> {
    if let Some(g) = g.read_lock::<Gains>() {
        if g.normalized {
            return err("bench_system: the gains are normalized (starred); convert them with g.physical(b)");
        }
        return Ok(g.clone());
    }
    if let Some(map) = g.read_lock::<Map>() {
        check_options(&map, "bench_system gains", &["kp", "ki", "kd", "td"])?;
        let get = |k: &str| -> Res<f64> { Ok(opt_num(&map, k, "bench_system gains")?.unwrap_or(0.0)) };
        return Ok(Gains { kp: get("kp")?, ki: get("ki")?, kd: get("kd")?, td: get("td")?, ..Gains::default() });
    }
    err(format!("bench_system: gains must be a Gains object or a map #{{ kp, ki, kd, td }}, got {}", type_of(g)))
}

/// The closed-loop bench (module doc): the options mapped onto
/// [`torsion_experiments::Experiment`], whose description the `System` handles.
pub fn bench_system(b: &Bench, controller: &str, gains: &Dynamic, opts: &Map) -> Res<System> {
    const W: &str = "bench_system";
    check_options(opts, W, OPTIONS)?;
    let controller: Controller = controller.parse().or_else(|e| err(format!("{W}: {e}")))?;
    let g = physical_gains(gains)?;
    let p = b.p;
    let mut x = Experiment::new(p, controller, g.core());
    x.step = opt_num(opts, "step", W)?.unwrap_or(x.step);
    x.t_step = opt_num(opts, "t_step", W)?.unwrap_or(x.t_step);
    x.limit = opt_num(opts, "limit", W)?.unwrap_or(x.limit);
    x.encoder = opt_bool(opts, "encoder", W)?.unwrap_or(x.encoder);
    let backlash = opt_num(opts, "backlash", W)?.unwrap_or(0.0);
    if opt_bool(opts, "split", W)?.unwrap_or(false) || backlash != 0.0 {
        x.layout = Layout::Split(Mesh::suggested(&p, backlash));
    }
    x.load_torque = opt_num(opts, "load_torque", W)?.unwrap_or(0.0);
    x.t_load = opt_num(opts, "t_load", W)?.unwrap_or(0.0);
    x.base_step = opt_num(opts, "h", W)?;
    if let Some(method) = opts.get("method") {
        x.method = Some(int(method, "bench_system: option 'method'")? as f64);
    }
    let desc = x.desc().or_else(|e| err(format!("{W}: {e}")))?;
    System::from_desc(desc).or_else(|e| err(format!("{W}: {e}")))
}

/// Register `Bench`, `bench` and `bench_system` with `e`.
pub fn register(e: &mut Engine) {
    e.build_type::<Bench>();
    e.register_fn("bench", |m: Dynamic, n: Dynamic| {
        Bench::new(int(&m, "bench(m, n): m")?, int(&n, "bench(m, n): n")?, 4)
    });
    e.register_fn("bench", |m: Dynamic, n: Dynamic, d: Dynamic| {
        Bench::new(int(&m, "bench: m")?, int(&n, "bench: n")?, int(&d, "bench: shaft_mm")?)
    });
    e.register_fn("bench_system", |b: Bench, c: &str, g: Dynamic| bench_system(&b, c, &g, &Map::new()));
    e.register_fn("bench_system", |b: Bench, c: &str, g: Dynamic, o: Map| bench_system(&b, c, &g, &o));
}
