//! The closed-loop speed-step experiment on the paper-000 bench ([`Experiment`]) as a
//! [`SystemDesc`] of the master.

use crate::bench::{bench_wiring, BenchNames, BenchParams, Layout};
use crate::error::Error;
use torsion_design::{Controller, Gain, Gains};
use torsion_master::{Connection, InstanceDesc, Record, SystemDesc};

/// The closed-loop speed-step experiment on the bench (000 Sec. IV) — the one
/// definition that the rhai `bench_system`, `torsion demo`, the perf workloads
/// and the sweeps build from ([`Experiment::desc`]).
///
/// ```text
///   ref (Step: amplitude step at t_step) ─► ctrl.r
///   ctrl (IP | MIP | MIPD, Ts, Kp, Ki[, Td][, Kd], u_min = −limit, u_max = limit) ─► ctrl.u ─► bench tau_m
///   bench phi_m ─► enc (Encoder, Ts, ppr) ─► enc.w ─► ctrl.y      (encoder: false → bench w_m ─► ctrl.y)
///   [dist (Step: load_torque at t_load) ─► bench tau_l]          (only when load_torque ≠ 0)
/// ```
///
/// The controller's own output limit `±limit` (with its anti-windup) is the
/// torque limit. Recorded columns, the same meaning everywhere:
///
/// | alias     | path            | meaning |
/// |-----------|-----------------|---------|
/// | `w_ref`   | `ref.y`         | speed reference (rad/s) |
/// | `w_m`     | bench `w_m`     | motor speed (rad/s) |
/// | `w_l`     | bench `w_l`     | load speed, referred to the motor side (rad/s) |
/// | `w_meas`  | `enc.w`         | measured speed (encoder count difference / Ts) |
/// | `tau_cmd` | `ctrl.u_unsat`  | controller output before its limit (N.m) |
/// | `tau`     | `ctrl.u`        | torque applied to the plant, after the limit (N.m) |
///
/// Instance names: `ref`, `ctrl`, `enc`, `dist` and the bench parts of
/// [`BenchNames::standard`] (`plant`, or `rotor`, `gear`, `drive`, `shaft`, `load`).
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// The bench: plant, sample time `Ts`, encoder resolution, torque limit.
    pub params: BenchParams,
    /// IP, m-IP or m-IPD (000 Fig. 2); its block kind is `controller.kind()`.
    pub controller: Controller,
    /// Physical gains: `K_p` (N.m.s/rad), `K_i` (N.m/rad), `K_d` (N.m.s²/rad; MIPD only,
    /// else 0), `T_d` (s; MIP and MIPD only, else 0).
    pub gains: Gains,
    /// Speed step amplitude (rad/s).
    pub step: f64,
    /// Time of the speed step (s).
    pub t_step: f64,
    /// Torque limit (N.m), > 0.
    pub limit: f64,
    /// Close the loop on the encoder's speed (else on the motor speed itself).
    pub encoder: bool,
    /// Model of the bench's mechanics.
    pub layout: Layout,
    /// Controller discretization method (the block's `method` parameter), if not the default.
    pub method: Option<f64>,
    /// Load torque step (N.m), onto `tau_l`; 0: no `dist` instance.
    pub load_torque: f64,
    /// Time of the load torque step (s).
    pub t_load: f64,
    /// Base step (s); `None`: `Ts` for [`Layout::TwoMass`], `Ts/10` for the split layout.
    pub base_step: Option<f64>,
}

impl BenchNames {
    /// The names of [`Experiment`]: `plant`; `rotor`, `gear`, `drive`, `shaft`, `load`.
    pub fn standard() -> Self {
        let n = |s: &str| s.to_string();
        BenchNames {
            two_mass: n("plant"),
            rotor: n("rotor"),
            mesh: n("gear"),
            drive: n("drive"),
            shaft: n("shaft"),
            load: n("load"),
        }
    }
}

impl Experiment {
    /// `controller` with the physical `gains` on the two-mass bench `params`: a 10 rad/s
    /// step at t = 0, the bench's torque limit, encoder feedback, base step `Ts`. A gain the
    /// controller does not have must be 0 ([`Controller::restrict`]); [`Experiment::desc`]
    /// refuses it otherwise.
    pub fn new(params: BenchParams, controller: Controller, gains: Gains) -> Self {
        Experiment {
            params,
            controller,
            gains,
            step: 10.0,
            t_step: 0.0,
            limit: params.torque_limit,
            encoder: true,
            layout: Layout::TwoMass,
            method: None,
            load_torque: 0.0,
            t_load: 0.0,
            base_step: None,
        }
    }

    /// The base step in use (see [`Experiment::base_step`]).
    pub fn h(&self) -> f64 {
        self.base_step.unwrap_or(match self.layout {
            Layout::TwoMass => self.params.ts,
            Layout::Split(_) => self.params.ts / 10.0,
        })
    }

    /// The experiment as a description (struct doc). Errors: a gain the controller
    /// does not have, a limit ≤ 0, a negative backlash.
    pub fn desc(&self) -> Result<SystemDesc, Error> {
        let kind = self.controller.kind();
        let bad = |option: &'static str, value: f64, allowed: &'static str| {
            Err(Error::BenchOption { controller: kind.to_string(), option, value, allowed })
        };
        if self.limit.is_nan() || self.limit <= 0.0 {
            return bad("limit", self.limit, "> 0 (N.m)");
        }
        if let Layout::Split(m) = self.layout {
            if m.alpha < 0.0 {
                return bad("backlash", m.alpha, ">= 0 (rad, motor side)");
            }
        }
        if !self.controller.has(Gain::Td) && self.gains.td != 0.0 {
            return bad("td", self.gains.td, "0: IP has no T_d");
        }
        if !self.controller.has(Gain::Kd) && self.gains.kd != 0.0 {
            return bad("kd", self.gains.kd, "0: only MIPD has K_d");
        }
        let p = &self.params;
        let mut d = SystemDesc::new(self.h());
        let inst = InstanceDesc::block;
        d.instances.push(inst("ref", "Step").with(&[("amplitude", self.step), ("t_step", self.t_step)]));
        let mut cp = vec![
            ("Kp", self.gains.kp),
            ("Ki", self.gains.ki),
            ("Ts", p.ts),
            ("u_max", self.limit),
            ("u_min", -self.limit),
        ];
        if self.controller.has(Gain::Td) {
            cp.push(("Td", self.gains.td));
        }
        if self.controller.has(Gain::Kd) {
            cp.push(("Kd", self.gains.kd));
        }
        if let Some(m) = self.method {
            cp.push(("method", m));
        }
        cp.sort_by(|a, b| a.0.cmp(b.0));
        d.instances.push(inst("ctrl", kind).with(&cp));
        d.instances.push(inst("enc", "Encoder").with(&[("Ts", p.ts), ("ppr", p.ppr as f64)]));
        let wiring = bench_wiring(p, self.layout, &BenchNames::standard());
        for part in &wiring.parts {
            let mut ps = part.params.clone();
            ps.sort_by(|a, b| a.0.cmp(b.0));
            d.instances.push(inst(&part.name, part.kind).with(&ps));
        }
        let ports = &wiring.ports;
        let mut conns: Vec<(&str, &str)> = wiring.connections.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
        conns.extend([
            ("ref.y", "ctrl.r"),
            (ports.phi_m.as_str(), "enc.phi"),
            (if self.encoder { "enc.w" } else { ports.w_m.as_str() }, "ctrl.y"),
            ("ctrl.u", ports.tau_m.as_str()),
        ]);
        if self.load_torque != 0.0 {
            d.instances.push(inst("dist", "Step").with(&[("amplitude", self.load_torque), ("t_step", self.t_load)]));
            conns.push(("dist.y", ports.tau_l.as_str()));
        }
        d.connections = conns.into_iter().map(|(a, b)| Connection { from: a.into(), to: b.into() }).collect();
        for (path, alias) in [
            ("ref.y", "w_ref"),
            (ports.w_m.as_str(), "w_m"),
            (ports.w_l.as_str(), "w_l"),
            ("enc.w", "w_meas"),
            ("ctrl.u_unsat", "tau_cmd"),
            ("ctrl.u", "tau"),
        ] {
            d.recording.vars.push(Record { path: path.into(), alias: alias.into() });
        }
        Ok(d)
    }
}
