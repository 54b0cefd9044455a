//! The papers' experiments that the benchmarks and the comparison run: the IP bench experiment
//! of 000 Sec. IV, the q-sweep variant of it, its linear loop, the backlash bench on a fine
//! mechanical base step and the Monte Carlo study of the IP bench.
//!
//! # The IP bench experiment (000 Sec. IV, Fig. 13) — [`paper_ip`]
//! [`Experiment`] on bench (m, n) = (0, 5) with the 4 mm shaft
//! (`q` = 0.2751), four instances:
//! ```text
//!   ref: Step(0 → 10 rad/s at t = 0) ──r──► ctrl: IP (Ts = 1 ms, Tustin, ±3.84 N·m, clamping) ──u──► plant.tau_m
//!   enc.w ─────────────────────────y──►
//!   plant: TwoMass (bench (0, 5)) ── phi_m ──► enc: Encoder (8000 ppr, Ts = 1 ms)
//! ```
//! The controller's own output limit is the torque limit (`tau` = `ctrl.u`, `tau_cmd` =
//! `ctrl.u_unsat`). Gains: `design_ip(q).gains.denormalize(jm, ω_a, q)` (000 eqs. 7–10, 23).
//! Base step `h` = 1 ms (= `Ts`; the TwoMass plant is the exact ZOH solution for the held
//! torque, so a finer base step changes nothing but the cost), [`T_END`] = 4 s, 4000 base steps,
//! every block at rate 1 (Gauss–Seidel coupling: no added delay). The 10 rad/s step keeps the
//! IP loop well clear of the torque limit (peak command ≈ 0.3 N·m, see the tests).
//!
//! # Sweep plant ([`for_q`])
//! The experiment of one run of `torsion sweep` ([`crate::qsweep::experiment`]): the
//! load side of the bench case (0, 5) (`jl`, `ks`, hence `ω_a` = 10.31 rad/s) with the motor
//! inertia chosen for the inertia ratio, `jm = q jl/(1 − q)` (000 eq. 5). The time scale
//! `1/ω_a` is then the same for every `q`, so one 4 s horizon fits the whole sweep.
//!
//! # Linear loop ([`linear_desc`])
//! The same design without encoder and limit, for linear tools (python-control, scipy).
//!
//! # Backlash bench ([`backlash_bench`])
//! The experiment in [`Layout::Split`] with the suggested mesh ([`Mesh::suggested`]):
//! `rotor Inertia(Jm0) — Backlash(α, Km = 100 ks, cm) — drive Inertia(j_drive) — Shaft(ks) — load Inertia(jl)`,
//! the motor encoder on the rotor, controller and encoder at `Ts` = 1 ms on a mechanical base
//! step [`BACKLASH_H`] = 10 µs (rate 100): the mesh mode `ω_g ≈ 335 rad/s` gives `ω_g h = 0.0034`,
//! well inside the explicit-coupling limit `ω_g h < 4 ζ_g = 0.4` (see `torsion_blocks::mech::backlash`).
//!
//! # Monte Carlo study ([`monte_carlo_study`])
//! [`paper_ip`] with `plant.Jl` uniform in ±20 %, the figures of `torsion sweep`.

use crate::bench::{BenchParams, Layout, Mesh};
use crate::design;
use crate::error::Error;
use crate::experiment::Experiment;
use torsion_design::Controller;
use torsion_master::study::{Dist, Plan, Study};
use torsion_master::SystemDesc;

/// Horizon of the benchmark experiments (s).
pub const T_END: f64 = 4.0;

/// The IP bench experiment of 000 Fig. 13 (module docs): bench (0, 5), 4 mm shaft, `q` = 0.2751.
pub fn paper_ip() -> Result<Experiment, Error> {
    let p = BenchParams::paper(0, 5)?;
    let g = design::cra(&p, Controller::Ip)?.gains;
    Ok(Experiment::new(p, Controller::Ip, g))
}

/// The sweep plant at inertia ratio `q` under `ctrl` (IP or m-IP, module docs).
pub fn for_q(ctrl: Controller, q: f64) -> Result<Experiment, Error> {
    if !(q > 0.0 && q < 1.0) {
        return Err(Error::BadQ { q });
    }
    crate::qsweep::experiment(ctrl.kind(), q).map_err(|what| Error::BadSweep { what })
}

/// Number of base steps of `e` over [`T_END`].
pub fn steps(e: &Experiment) -> u64 {
    (T_END / e.h()).round() as u64
}

/// The linear closed loop of `e`'s design: `e` without encoder (the controller reads the
/// motor speed, the `enc` instance, its connection and its column removed), its limit at the
/// block's default ±1e9 N·m and anti-windup off (`ctrl.aw = 0`). Instances `ref`, `ctrl`, `plant`.
pub fn linear_desc(e: &Experiment) -> Result<SystemDesc, Error> {
    let lin = Experiment { encoder: false, limit: 1e9, ..e.clone() };
    let mut d = lin.desc()?;
    let on_enc = |path: &str| path.split_once('.').is_some_and(|(i, _)| i == "enc");
    d.instances.retain(|i| i.name != "enc");
    d.connections.retain(|c| !on_enc(&c.from) && !on_enc(&c.to));
    d.recording.vars.retain(|r| !on_enc(&r.path));
    d.set_param("ctrl.aw", 0.0)?;
    Ok(d)
}

/// Mechanical base step of the backlash bench (s): rate 100 for the 1 ms controller and encoder.
pub const BACKLASH_H: f64 = 1e-5;

/// The backlash bench (module docs): [`paper_ip`] in the split layout with the suggested mesh
/// of half-gap `alpha` (rad, motor side) on the base step [`BACKLASH_H`].
pub fn backlash_bench(alpha: f64) -> Result<Experiment, Error> {
    let mut e = paper_ip()?;
    e.layout = Layout::Split(Mesh::suggested(&e.params, alpha));
    e.base_step = Some(BACKLASH_H);
    Ok(e)
}

/// The IP bench experiment of 000 Fig. 13 as a study of `n` Monte Carlo rows
/// ([`torsion_master::study`]): [`paper_ip`]'s description, `plant.Jl` uniform in ±20 %, 4 s
/// at 1 ms, the figures of `torsion sweep` (`w_l` overshoot, settling time and `ss_error`
/// against the step; `tau` max and fraction at the limit), seed 1.
pub fn monte_carlo_study(n: usize) -> Result<Study, Error> {
    let e = paper_ip()?;
    let (metrics, options) = crate::qsweep::metrics(&e);
    let jl = e.params.jl;
    let plan = Plan::MonteCarlo {
        paths: vec!["plant.Jl".into()],
        dists: vec![Dist::Uniform { lo: 0.8 * jl, hi: 1.2 * jl }],
        n,
        seed: 1,
    };
    Study::new(e.desc()?, T_END, plan, metrics, options).map_err(|e| Error::BadSweep { what: e.to_string() })
}
