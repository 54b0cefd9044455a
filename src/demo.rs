//! `torsion demo`: the built-in demonstration run of the master.
//!
//! The paper-000 test bench at `q = 0.2751` (`m, n = 0, 5`, 4 mm shaft, 000
//! Sec. IV, Fig. 13) under IP control:
//!
//! [`torsion_experiments::Experiment`] — the one closed-loop bench experiment that scripts'
//! `bench_system` and the sweeps build too:
//!
//! ```text
//!   ref (Step) ──r──► ctrl (IP, Ts = 1 ms, limit ±3.84 N.m) ──u──► plant.tau_m
//!                       ▲ y                                          │
//!                       └── enc.w ◄── enc (Encoder 8000 ppr, Ts = 1 ms) ◄── plant.phi_m
//! ```
//!
//! - plant: [`Layout::TwoMass`] (exact ZOH), all quantities referred to the motor side (`w_l` is
//!   the referred load speed, physical `w_l/Ng`);
//! - gains: [`torsion_experiments::design::cra`], i.e. `design_ip(q)` (000 eq. 23, normalized),
//!   then `Gains::denormalize(jm, ω_a, q)` (000 eqs. 7–8); the controller's own limit is the
//!   actuator's ±3.84 N.m, with its anti-windup (conditional integration);
//! - the motor encoder quantizes the speed to `2π/(8000·1 ms) = 0.7854 rad/s`;
//! - base step 0.1 ms for the plant, the encoder and the controller every 10 base
//!   steps (rates derived from their sample times); one CSV row per 1 ms.
//!
//! Output `DIR/demo/ip_bench.json`, the system description that ran (input of `torsion simulate`,
//! `codegen`, `export-ssp`), and `DIR/demo/bench_ip.csv`, columns `time, w_ref, w_m, w_l, w_meas, tau_cmd, tau`:
//! reference, motor and load speed, encoder speed (rad/s), the controller's output before its
//! limit `ctrl.u_unsat` and the applied torque `ctrl.u` (N.m). The printed report gives the gains,
//! the overshoot and 2 % settling time of the load speed ([`torsion_master::metrics::step_info`],
//! python-control's definition) and the final errors.

use anyhow::Context;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use torsion_blocks::plant::BenchParams;
use torsion_design::{Controller, Gains};
use torsion_experiments::bench::Layout;
use torsion_experiments::{design, Experiment};
use torsion_master::metrics::{step_info, StepOptions};

/// Height of the speed reference step (rad/s, motor side).
pub const W_REF: f64 = 20.0;
/// Time of the reference step (s).
pub const T_STEP: f64 = 0.1;
/// End of the run (s).
pub const T_END: f64 = 3.0;
/// Base step of the plant (s).
pub const BASE_STEP: f64 = 1e-4;
/// Band of the settling time, relative to the step height.
pub const SETTLING_BAND: f64 = 0.02;
/// Window at the end of the run over which the final errors are averaged (s).
pub const FINAL_WINDOW: f64 = 0.5;

/// File name of the written system description, in `DIR/demo/`.
pub const DESC_FILE: &str = "ip_bench.json";

/// CSV columns, in order.
pub const COLUMNS: [&str; 7] = ["time", "w_ref", "w_m", "w_l", "w_meas", "tau_cmd", "tau"];

/// What the demo measured.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoOutcome {
    /// The bench case that ran (`m, n = 0, 5`, q = 0.2751).
    pub bench: BenchParams,
    /// Normalized IP gains `Kp*, Ki*` (000 eq. 23; `Kd* = Td* = 0`).
    pub normalized: Gains,
    /// Physical IP gains `Kp` (N.m.s/rad), `Ki` (N.m/rad) (000 eqs. 7–8; `Kd = Td = 0`).
    pub gains: Gains,
    /// Load-speed overshoot over the final value (%, python-control's `step_info`).
    pub overshoot_pct: f64,
    /// Time after the step from which `|w_l − w_f| ≤ 2 % |w_f − w_l(t_step)|` for good, `w_f`
    /// the last sample (s; python-control's `step_info`); `None` when not settled.
    pub settling_time: Option<f64>,
    /// Mean of `w_l − W_REF` over the last [`FINAL_WINDOW`] (rad/s).
    pub final_error_wl: f64,
    /// Mean of `w_m − W_REF` over the last [`FINAL_WINDOW`] (rad/s).
    pub final_error_wm: f64,
    /// Largest `|tau|` applied (N.m).
    pub peak_torque: f64,
    /// Base steps taken.
    pub steps: u64,
    /// Wall-clock time of the run.
    pub wall: std::time::Duration,
    /// The CSV written.
    pub csv: PathBuf,
}

/// Run the demo, write `out/demo/bench_ip.csv` and `out/demo/ip_bench.json`, and return the printed report.
pub fn run(out: &Path) -> anyhow::Result<String> {
    let o = simulate(out)?;
    let mut r = String::new();
    let p = &o.bench;
    writeln!(r, "torsion demo: 000 test bench under IP control (000 Sec. IV, Fig. 13)")?;
    writeln!(
        r,
        "  bench (m, n) = ({}, {}), {} mm shaft: Jm = {:.5e} kg.m2, Jl = {:.5e} kg.m2, Ks = {:.4} N.m/rad (motor side)",
        p.m, p.n, p.shaft_mm, p.jm, p.jl, p.ks
    )?;
    writeln!(r, "  q = {:.4}, w_a = {:.3} rad/s, w_r = {:.3} rad/s", p.q, p.wa, p.wr)?;
    writeln!(
        r,
        "  IP gains (eq. 23): Kp* = {:.4}, Ki* = {:.4} -> Kp = {:.5} N.m.s/rad, Ki = {:.5} N.m/rad (eqs. 7-8)",
        o.normalized.kp, o.normalized.ki, o.gains.kp, o.gains.ki
    )?;
    writeln!(
        r,
        "  encoder {} ppr at {} ms (speed quantum {:.4} rad/s), torque limit +/-{} N.m, base step {} ms",
        p.ppr,
        p.ts * 1e3,
        p.speed_quantum(),
        p.torque_limit,
        BASE_STEP * 1e3
    )?;
    writeln!(
        r,
        "  speed step {W_REF} rad/s at t = {T_STEP} s, run to {T_END} s ({} base steps, {:.0?})",
        o.steps, o.wall
    )?;
    writeln!(r, "  load speed overshoot      {:.2} %", o.overshoot_pct)?;
    match o.settling_time {
        Some(ts) => writeln!(r, "  load speed settling (2 %) {ts:.3} s after the step")?,
        None => writeln!(r, "  load speed settling (2 %) not settled by {T_END} s")?,
    }
    writeln!(
        r,
        "  final error (mean of last {FINAL_WINDOW} s): load {:+.2e} rad/s, motor {:+.2e} rad/s",
        o.final_error_wl, o.final_error_wm
    )?;
    writeln!(r, "  peak torque {:.3} N.m (limit {} N.m)", o.peak_torque, p.torque_limit)?;
    writeln!(r, "  wrote {} and {}", o.csv.display(), o.csv.with_file_name(DESC_FILE).display())?;
    Ok(r)
}

/// Build and run the demo system, write the CSV, compute the step metrics.
pub fn simulate(out: &Path) -> anyhow::Result<DemoOutcome> {
    let bench = BenchParams::paper(0, 5)?;
    let designed = design::cra(&bench, Controller::Ip).context("IP design of 000 eq. 23 and eqs. 7-8")?;
    let mut x = Experiment::new(bench, Controller::Ip, designed.gains);
    (x.step, x.t_step, x.layout, x.base_step) = (W_REF, T_STEP, Layout::TwoMass, Some(BASE_STEP));
    let mut desc = x.desc()?;
    desc.recording.every = (bench.ts / BASE_STEP).round() as u64;
    let sim = desc.simulate(T_END, |_| {})?;
    let r = &sim.recorder;

    let dir = out.join("demo");
    let csv = dir.join("bench_ip.csv");
    crate::cli::write_recording(r, &csv)?;
    let json = dir.join(DESC_FILE);
    {
        use torsion_core::output::{add_to_manifest, write_bytes, Replace};
        write_bytes(&json, Replace::Listed, desc.to_json().as_bytes())?;
        add_to_manifest(&dir, &[DESC_FILE.to_string()])?;
    }

    let col = |a: &str| r.series(a).with_context(|| format!("column {a}"));
    let (t, wl, wm, tau) = (r.time(), col("w_l")?, col("w_m")?, col("tau")?);
    let opts = StepOptions { t_step: Some(T_STEP), settling: SETTLING_BAND, ..StepOptions::default() };
    let info = step_info(t, wl, &opts).context("step_info of the load speed")?;
    let tail = |x: &[f64]| {
        let v: Vec<f64> =
            t.iter().zip(x).filter(|(&ti, _)| ti > T_END - FINAL_WINDOW).map(|(_, &w)| w - W_REF).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    Ok(DemoOutcome {
        bench,
        normalized: designed.normalized(),
        gains: designed.gains,
        overshoot_pct: info.overshoot,
        settling_time: info.settled.then_some(info.settling_time),
        final_error_wl: tail(wl),
        final_error_wm: tail(wm),
        peak_torque: tau.iter().fold(0.0, |m, x| m.max(x.abs())),
        steps: sim.result.step_count,
        wall: sim.result.wall,
        csv,
    })
}
