//! One-command design of a speed loop for a two-mass plant read from a file (`torsion design`,
//! the rhai `design(plant, controller, opts)`; docs/commissioning.md, section "Design").
//!
//! ```text
//!   plant.json {"params": {Jm, Jl, Ks, b, bm, bl}, "uncertainty": {w, delta}?}  ─► PlantFile::parse
//!   IP | MIP | MIPD:  q = Jm/(Jm+Jl) ─► design::cra (000 eqs. 23, 41, Sec. III-C) ─► eqs. 7–10
//!   PI:   (r, ξ_z) of 001 eqs. 4–5, ω* = --omega-star or argmax J1 (eq. 21), ω* ≤ ω_δmax (eq. 24)
//!         ─► partial pole placement (eqs. 15–16) ─► K_p = Jm ω_z K̂_p, K_i = Jm ω_z² K̂_i
//!   PID:  the same on the shifted plant r̄ (eq. 26), K̂_d = K_d/Jm, τ̂ = τ ω_z
//!   ─► Commissioned: gains, stability, predicted step metrics ─► system_desc (a SystemDesc)
//! ```
//!
//! The design uses `Jm, Jl, Ks, b`; the viscous frictions `bm`, `bl` of the file go into the
//! simulated plant (system.json) only. The predicted step is the exact step response of the
//! continuous closed loop (reference → load speed): the sampled controller, the encoder and the
//! torque limit of system.json are not in it.
//!
//! `ω_δmax` from a sampled uncertainty: the file gives `|δ(iω_k)|` on a grid `ω_k` (rad/s), so
//! eq. 24 is checked on that grid, `max_k |T(iω_k)| |δ_k| < 1`, with the scan-and-bisect of
//! [`torsion_design::robust::omega_delta_max`] over `(0, ω*_max]`.

use serde::Serialize;
use serde_json::Value;
use std::fmt;
use torsion_design::closed_loop::normalized_loops;
use torsion_design::indices::{j1_argmax, j1_of, j2, DEFAULT_M_T};
use torsion_design::pid::{place_pid_shifted, shifted_plant};
use torsion_design::placement::{omega_max, place_pi, Limit};
use torsion_design::{ClosedLoop, Controller, DesignError, NormalizedPlant, Pid2Dof, Tf, TwoMass};
use torsion_master::metrics::{step_info, StepInfo, StepOptions};
use torsion_master::{Connection, InstanceDesc, Record, SystemDesc};

/// Grid points of the `ω*` scans (J1 argmax, `ω_δmax`).
pub const SCAN_POINTS: usize = 200;
/// Largest number of uncertainty samples read from a plant file.
pub const MAX_UNCERTAINTY_POINTS: usize = 100_000;

/// A failed design: the JSON path, option or design step, with the value and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CommissionError {
    /// The plant file is not what identify writes.
    #[error("plant file: {path}: {message}")]
    Plant {
        /// JSON path, e.g. `params.Jm`.
        path: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A design option is out of range or missing.
    #[error("{option}: {message}")]
    Option {
        /// The option, e.g. `--omega-star`.
        option: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// The design math refused (message of [`DesignError`], with the step).
    #[error("{step}: {source}")]
    Design {
        /// The design step, e.g. `PI placement at ω* = 40 rad/s`.
        step: String,
        /// The error as it is.
        source: DesignError,
    },
}

fn design_err(step: impl Into<String>) -> impl FnOnce(DesignError) -> CommissionError {
    let step = step.into();
    move |source| CommissionError::Design { step, source }
}

fn opt_err<T>(option: &str, message: impl Into<String>) -> Result<T, CommissionError> {
    Err(CommissionError::Option { option: option.into(), message: message.into() })
}

/// The controller to design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Kind {
    /// IP of 000 (eq. 23).
    #[serde(rename = "IP")]
    Ip,
    /// m-IP of 000 (eq. 41).
    #[serde(rename = "MIP")]
    Mip,
    /// m-IPD of 000 (Sec. III-C).
    #[serde(rename = "MIPD")]
    Mipd,
    /// 2DoF PI of 001 (eqs. 15–16).
    #[serde(rename = "PI")]
    Pi,
    /// 2DoF PID of 001 (eq. 26).
    #[serde(rename = "PID")]
    Pid,
}

impl Kind {
    /// The name as on the command line (`IP`, `MIP`, `MIPD`, `PI`, `PID`).
    pub fn name(self) -> &'static str {
        match self {
            Kind::Ip => "IP",
            Kind::Mip => "MIP",
            Kind::Mipd => "MIPD",
            Kind::Pi => "PI",
            Kind::Pid => "PID",
        }
    }
    /// The block kind of the controller in system.json.
    pub fn block(self) -> &'static str {
        match self {
            Kind::Pi => "PI2DoF",
            Kind::Pid => "PID2DoF",
            k => k.name(),
        }
    }
    fn cra(self) -> Option<Controller> {
        match self {
            Kind::Ip => Some(Controller::Ip),
            Kind::Mip => Some(Controller::Mip),
            Kind::Mipd => Some(Controller::Mipd),
            _ => None,
        }
    }
}

impl std::str::FromStr for Kind {
    type Err = CommissionError;
    /// Case-insensitive; `m-IP`, `m-IPD` are accepted for MIP, MIPD.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.trim().to_ascii_uppercase().replace('-', "").as_str() {
            "IP" => Kind::Ip,
            "MIP" => Kind::Mip,
            "MIPD" => Kind::Mipd,
            "PI" => Kind::Pi,
            "PID" => Kind::Pid,
            _ => return opt_err("--controller", format!("'{s}' is unknown; allowed: IP, MIP, MIPD, PI, PID")),
        })
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The plant parameters of a plant file (SI units, the TwoMass block's names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlantParams {
    /// Motor inertia (kg.m2), > 0.
    #[serde(rename = "Jm")]
    pub jm: f64,
    /// Load inertia (kg.m2), > 0.
    #[serde(rename = "Jl")]
    pub jl: f64,
    /// Shaft stiffness (N.m/rad), > 0.
    #[serde(rename = "Ks")]
    pub ks: f64,
    /// Shaft damping (N.m.s/rad), ≥ 0.
    pub b: f64,
    /// Motor viscous friction (N.m.s/rad), ≥ 0.
    pub bm: f64,
    /// Load viscous friction (N.m.s/rad), ≥ 0.
    pub bl: f64,
}

/// The multiplicative uncertainty bound `|δ(iω_k)|` on `ω_k` (rad/s) (001 eq. 23).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Uncertainty {
    /// Frequencies (rad/s), > 0, increasing.
    pub w: Vec<f64>,
    /// `|δ|` at each frequency, ≥ 0.
    pub delta: Vec<f64>,
}

/// What the design reads of a plant file (identify's plant.json; other keys are ignored).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlantFile {
    /// `params`.
    pub params: PlantParams,
    /// `uncertainty`, if present.
    pub uncertainty: Option<Uncertainty>,
}

fn plant_err<T>(path: &str, message: impl Into<String>) -> Result<T, CommissionError> {
    Err(CommissionError::Plant { path: path.into(), message: message.into() })
}

/// A finite number (so the range checks below need no NaN guard).
fn number(v: &Value, path: &str) -> Result<f64, CommissionError> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => plant_err(path, format!("{v} is not a finite number")),
    }
}

impl PlantFile {
    /// Parse the JSON text of a plant file: `params.{Jm, Jl, Ks}` required and > 0, `b`, `bm`,
    /// `bl` optional (0) and ≥ 0; `uncertainty.{w, delta}` optional, equal lengths, `w` > 0
    /// increasing, `delta` ≥ 0.
    pub fn parse(text: &str) -> Result<Self, CommissionError> {
        let v: Value = serde_json::from_str(text).or_else(|e| plant_err("$", format!("not JSON: {e}")))?;
        Self::from_value(&v)
    }

    /// [`PlantFile::parse`] of a JSON value.
    pub fn from_value(v: &Value) -> Result<Self, CommissionError> {
        if !v.is_object() {
            return plant_err("$", "must be an object with \"params\"");
        }
        if let Some(k) = v.get("kind") {
            if k.as_str() != Some("TwoMass") {
                return plant_err("kind", format!("{k} is not supported; allowed: \"TwoMass\""));
            }
        }
        let p = v.get("params").filter(|p| p.is_object());
        let Some(p) = p else { return plant_err("params", "missing (an object with Jm, Jl, Ks[, b, bm, bl])") };
        let get = |name: &str, required: bool| -> Result<f64, CommissionError> {
            let path = format!("params.{name}");
            let x = match p.get(name) {
                None if required => return plant_err(&path, "missing"),
                None => 0.0,
                Some(x) => number(x, &path)?,
            };
            if required && x <= 0.0 {
                return plant_err(&path, format!("{x} is out of range; allowed: > 0"));
            }
            if x < 0.0 {
                return plant_err(&path, format!("{x} is out of range; allowed: >= 0"));
            }
            Ok(x)
        };
        let params = PlantParams {
            jm: get("Jm", true)?,
            jl: get("Jl", true)?,
            ks: get("Ks", true)?,
            b: get("b", false)?,
            bm: get("bm", false)?,
            bl: get("bl", false)?,
        };
        let uncertainty = match v.get("uncertainty") {
            None | Some(Value::Null) => None,
            Some(u) => Some(Self::uncertainty(u)?),
        };
        Ok(PlantFile { params, uncertainty })
    }

    fn uncertainty(u: &Value) -> Result<Uncertainty, CommissionError> {
        let arr = |name: &str| -> Result<Vec<f64>, CommissionError> {
            let path = format!("uncertainty.{name}");
            let Some(a) = u.get(name).and_then(Value::as_array) else {
                return plant_err(&path, "missing (an array of numbers)");
            };
            if a.len() > MAX_UNCERTAINTY_POINTS {
                return plant_err(&path, format!("{} points; at most {MAX_UNCERTAINTY_POINTS}", a.len()));
            }
            a.iter().enumerate().map(|(i, x)| number(x, &format!("{path}[{i}]"))).collect()
        };
        let (w, delta) = (arr("w")?, arr("delta")?);
        if w.len() != delta.len() || w.is_empty() {
            return plant_err(
                "uncertainty",
                format!("w has {} and delta {} points; need the same number, at least 1", w.len(), delta.len()),
            );
        }
        for i in 0..w.len() {
            if w[i] <= 0.0 || (i > 0 && w[i] <= w[i - 1]) {
                return plant_err(&format!("uncertainty.w[{i}]"), format!("{}: need > 0 and increasing", w[i]));
            }
            if delta[i] < 0.0 {
                return plant_err(&format!("uncertainty.delta[{i}]"), format!("{}: need >= 0", delta[i]));
            }
        }
        Ok(Uncertainty { w, delta })
    }

    /// The plant of the design math (`Jm, Jl, Ks, b`).
    pub fn two_mass(&self) -> Result<TwoMass, CommissionError> {
        let p = &self.params;
        TwoMass::new(p.jm, p.jl, p.ks, p.b).map_err(design_err("plant"))
    }
}

/// Design options (the command line's, the rhai map's).
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The controller.
    pub controller: Kind,
    /// `ξ*` of the placed pair (PI, PID), default 1.
    pub xi_star: f64,
    /// `ω*` (rad/s) given by hand (PI, PID).
    pub omega_star: Option<f64>,
    /// Set-point weight `w_p` (PI, PID); with no `ω*` given, `ω*` is the J1 argmax for it.
    pub wp: Option<f64>,
    /// `M_T` of J1 (eq. 21), default √2.
    pub mt: f64,
    /// `K_d` (N.m.s²/rad, PID), > −Jm.
    pub kd: f64,
    /// Derivative filter `τ` (s, PID), > 0.
    pub tau: f64,
    /// Controller sample time (s), default 1 ms.
    pub ts: f64,
    /// Torque limit (N.m), none: unlimited.
    pub limit: Option<f64>,
    /// The controller block's discretization `method` (0..=3), none: the block's default.
    pub method: Option<u32>,
    /// Close the loop on an encoder of this many pulses per revolution (none: on the motor speed).
    pub encoder: Option<u32>,
    /// Reference step (rad/s), default 10.
    pub step: f64,
}

impl Options {
    /// The defaults for `controller`.
    pub fn new(controller: Kind) -> Self {
        Options {
            controller,
            xi_star: 1.0,
            omega_star: None,
            wp: None,
            mt: DEFAULT_M_T,
            kd: 0.0,
            tau: 1e-3,
            ts: 1e-3,
            limit: None,
            method: None,
            encoder: None,
            step: 10.0,
        }
    }

    fn check(&self) -> Result<(), CommissionError> {
        let pos = |name: &str, x: f64, hi: f64, unit: &str| {
            if x.is_finite() && x > 0.0 && x <= hi {
                Ok(())
            } else {
                opt_err(name, format!("{x} is out of range; allowed: (0, {hi}] {unit}"))
            }
        };
        pos("--ts", self.ts, 1.0, "s")?;
        pos("--xi-star", self.xi_star, 100.0, "")?;
        pos("--mt", self.mt, 1e6, "")?;
        pos("--tau", self.tau, 1e3, "s")?;
        if !(self.step.is_finite() && self.step != 0.0 && self.step.abs() <= 1e6) {
            return opt_err("--step", format!("{} is out of range; allowed: nonzero, |step| <= 1e6 rad/s", self.step));
        }
        if let Some(w) = self.omega_star {
            pos("--omega-star", w, 1e7, "rad/s")?;
        }
        if let Some(l) = self.limit {
            pos("--limit", l, 1e9, "N.m")?;
        }
        if let Some(wp) = self.wp {
            if !(0.0..=1.0).contains(&wp) {
                return opt_err("--wp", format!("{wp} is out of range; allowed: [0, 1]"));
            }
        }
        if let Some(m) = self.method {
            if m > 3 {
                return opt_err("--method", format!("{m} is out of range; allowed: 0, 1, 2, 3"));
            }
        }
        if self.encoder == Some(0) {
            return opt_err("--encoder", "0 is out of range; allowed: 1 ..= 1e9 pulses per revolution");
        }
        let pid_only = |name: &str, set: bool| {
            if set && self.controller != Kind::Pid {
                opt_err(name, format!("is for --controller PID, not {}", self.controller))
            } else {
                Ok(())
            }
        };
        pid_only("--kd", self.kd != 0.0)?;
        if self.controller.cra().is_some() && (self.omega_star.is_some() || self.wp.is_some()) {
            return opt_err(
                if self.omega_star.is_some() { "--omega-star" } else { "--wp" },
                format!("is for --controller PI or PID, not {} (the CRA design has no ω*)", self.controller),
            );
        }
        if self.controller.cra().is_none() && self.omega_star.is_none() && self.wp.is_none() {
            return opt_err(
                "--controller",
                format!(
                    "{} needs a way to choose ω*: give --omega-star W (rad/s) or --wp WP (ω* = argmax J1 of 001 eq. 21)",
                    self.controller
                ),
            );
        }
        Ok(())
    }
}

/// The step metrics of the load speed (the master's `step_info`, times in s, overshoot in %).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepMetrics {
    /// 10–90 % rise time (s).
    pub rise_time: f64,
    /// 2 % settling time (s).
    pub settling_time: f64,
    /// Overshoot (%).
    pub overshoot: f64,
    /// Peak load speed (rad/s).
    pub peak: f64,
    /// Time of the peak (s).
    pub peak_time: f64,
}

impl From<StepInfo> for StepMetrics {
    fn from(s: StepInfo) -> Self {
        StepMetrics {
            rise_time: s.rise_time,
            settling_time: s.settling_time,
            overshoot: s.overshoot,
            peak: s.peak,
            peak_time: s.peak_time,
        }
    }
}

/// The physical gains (000 eqs. 7–10 for IP/MIP/MIPD; 001 step 6 for PI/PID).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhysicalGains {
    /// `K_p` (N.m.s/rad).
    pub kp: f64,
    /// `K_i` (N.m/rad).
    pub ki: f64,
    /// `K_d` (N.m.s²/rad); 0 for IP, MIP, PI.
    pub kd: f64,
    /// `T_d` (s, MIP/MIPD) or the derivative filter `τ` (s, PID); 0 otherwise.
    pub td: f64,
}

/// The 001 quantities of a PI/PID design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlacementInfo {
    /// The placed `ω*` (rad/s).
    pub w_star: f64,
    /// The placed `ξ*`.
    pub xi_star: f64,
    /// Set-point weight `w_p`.
    pub wp: f64,
    /// Set-point weight `w_d` (PID; 0).
    pub wd: f64,
    /// `ω*_max` (rad/s) of the admissible range (001 Sec. 3) and what sets it.
    pub w_max: f64,
    /// What sets `ω*_max`: `num_p`, `num_i`, `den`, `bound`.
    pub w_max_limit: &'static str,
    /// `ω_δmax` (rad/s, eq. 24) when the file has an uncertainty.
    pub w_delta_max: Option<f64>,
    /// The bound that chose `ω*`: `omega_star` (given), `J1` (argmax), or `omega_delta_max` (the cap).
    pub active_bound: &'static str,
    /// J1 (eq. 21): the −3 dB bandwidth (rad/s) when the peak is below `M_T`, else none.
    #[serde(rename = "J1")]
    pub j1: Option<f64>,
    /// J2 (eq. 22) of the normalized loop (dimensionless).
    #[serde(rename = "J2")]
    pub j2: f64,
    /// −3 dB bandwidth of reference → load speed (rad/s).
    pub bandwidth: Option<f64>,
    /// `‖P_l^cl‖∞`.
    pub peak: f64,
    /// `M_T` of J1.
    pub mt: f64,
    /// `‖T δ‖∞` on the uncertainty grid at the placed `ω*` (eq. 24), when known.
    pub robust_norm: Option<f64>,
}

/// A finished design: what design.json holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Commissioned {
    /// The controller.
    pub controller: Kind,
    /// The physical gains.
    pub gains: PhysicalGains,
    /// The normalized gains (000 starred gains; 001 hatted gains `K̂_p, K̂_i, K̂_d, τ̂`).
    pub normalized: PhysicalGains,
    /// The plant as read.
    pub plant: PlantParams,
    /// `q`, `ω_a` (= ω_z), `ω_r`, `r`, `ξ_z` of the plant.
    pub q: f64,
    /// Antiresonance (rad/s).
    pub wa: f64,
    /// Resonance (rad/s).
    pub wr: f64,
    /// Resonance ratio `r` (001 eq. 5).
    pub r: f64,
    /// Antiresonance damping `ξ_z` (001 eq. 4).
    pub xi_z: f64,
    /// PI/PID: the 001 quantities.
    #[serde(flatten)]
    pub placement: Option<PlacementInfo>,
    /// `"stable"` or the violated Routh–Hurwitz condition of the continuous closed loop.
    pub stability: String,
    /// The closed loop is stable.
    pub stable: bool,
    /// Reference step (rad/s) of the prediction and of system.json.
    pub step: f64,
    /// Predicted step metrics of the load speed (exact continuous response, module doc).
    pub predicted: Option<StepMetrics>,
    /// Controller sample time (s).
    pub ts: f64,
    /// Torque limit (N.m).
    pub limit: Option<f64>,
    /// Discretization method of the controller block.
    pub method: Option<u32>,
    /// Encoder pulses per revolution.
    pub encoder: Option<u32>,
    /// Stop time of system.json (s).
    pub stop_time: f64,
    /// Reference → load speed of the continuous loop, in the normalized time unit `1/ω_a`.
    #[serde(skip)]
    pub pl: Option<Tf>,
    /// PI/PID: the complementary sensitivity `T` of eq. 24 (normalized frequency `ω/ω_a`).
    #[serde(skip)]
    pub t: Option<Tf>,
}

impl Commissioned {
    /// design.json's text (pretty JSON, newline-terminated).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }
}

fn limit_name(l: Limit) -> &'static str {
    match l {
        Limit::NumP => "num_p",
        Limit::NumI => "num_i",
        Limit::Den => "den",
        Limit::Bound => "bound",
    }
}

/// The load-speed step of `pl` (time unit `1/w0` s), scaled by `step`: metrics and a stop time.
fn predict(pl: &Tf, w0: f64, step: f64) -> Result<(StepMetrics, f64), CommissionError> {
    let mut t_end_n = 50.0;
    for _ in 0..6 {
        let (t, y) = pl.step(t_end_n, t_end_n / 20_000.0).map_err(design_err("predicted step response"))?;
        let t: Vec<f64> = t.iter().map(|x| x / w0).collect();
        let y: Vec<f64> = y.iter().map(|x| x * step).collect();
        let o = StepOptions { y0: Some(0.0), y_final: Some(step), ..StepOptions::default() };
        let s = step_info(&t, &y, &o)
            .map_err(|e| CommissionError::Option { option: "predicted step".into(), message: e.to_string() })?;
        if s.settled && s.settling_time < 0.5 * t_end_n / w0 {
            return Ok((s.into(), (2.0 * s.settling_time).max(1.1 * s.peak_time)));
        }
        t_end_n *= 4.0;
    }
    opt_err("predicted step", format!("the load speed does not settle within {} s", t_end_n / w0))
}

/// `max_k |T(iω_k/ω_z)| |δ_k|` (eq. 24 on the file's grid).
fn sampled_robust_norm(t: &Tf, u: &Uncertainty, wz: f64) -> f64 {
    u.w.iter().zip(&u.delta).map(|(w, d)| t.freq(w / wz).norm() * d).fold(0.0, f64::max)
}

/// `ω_δmax` (normalized) on `(0, w_max]` for the loop family `t_of(ω*)` (module doc).
fn sampled_omega_delta_max(
    w_max: f64,
    u: &Uncertainty,
    wz: f64,
    t_of: impl Fn(f64) -> Result<Tf, DesignError>,
) -> Result<f64, DesignError> {
    let ok = |w: f64| t_of(w).map(|t| sampled_robust_norm(&t, u, wz) < 1.0);
    let mut good = 0.0;
    for k in 1..=SCAN_POINTS {
        let w = w_max * k as f64 / SCAN_POINTS as f64;
        if ok(w)? {
            good = w;
            continue;
        }
        let mut bad = w;
        for _ in 0..200 {
            let m = 0.5 * (good + bad);
            if bad - good <= 1e-12 * w_max || m <= good || m >= bad {
                break;
            }
            if ok(m)? {
                good = m;
            } else {
                bad = m;
            }
        }
        return Ok(good);
    }
    Ok(w_max)
}

/// Design `o.controller` for the plant `f` (module doc).
pub fn design(f: &PlantFile, o: &Options) -> Result<Commissioned, CommissionError> {
    o.check()?;
    let tm = f.two_mass()?;
    let (q, wa) = (tm.q(), tm.wa());
    let mut c = Commissioned {
        controller: o.controller,
        gains: PhysicalGains { kp: 0.0, ki: 0.0, kd: 0.0, td: 0.0 },
        normalized: PhysicalGains { kp: 0.0, ki: 0.0, kd: 0.0, td: 0.0 },
        plant: f.params,
        q,
        wa,
        wr: tm.wr(),
        r: tm.r(),
        xi_z: tm.xi_z(),
        placement: None,
        stability: String::new(),
        stable: false,
        step: o.step,
        predicted: None,
        ts: o.ts,
        limit: o.limit,
        method: o.method,
        encoder: o.encoder,
        stop_time: 1.0,
        pl: None,
        t: None,
    };
    let pl = if let Some(ctrl) = o.controller.cra() {
        let d = ctrl.design(q).map_err(design_err(format!("{} design at q = {q}", o.controller)))?;
        let g = d.gains.denormalize(tm.jm, wa, q).map_err(design_err("gains, 000 eqs. 7–10"))?;
        let n = d.gains;
        c.gains = PhysicalGains { kp: g.kp, ki: g.ki, kd: g.kd, td: g.td };
        c.normalized = PhysicalGains { kp: n.kp, ki: n.ki, kd: n.kd, td: n.td };
        let cl = ClosedLoop::new(ctrl, q, n).map_err(design_err("closed loop"))?;
        c.stability = match cl.stability() {
            Ok(()) => "stable".into(),
            Err(v) => v.to_string(),
        };
        cl.reference_to_load()
    } else {
        let (np, sc) = tm.normalize().map_err(design_err("normalized plant, 001 eqs. 4–5, 10"))?;
        let kd_n = o.kd / tm.jm;
        let tau_n = o.tau * sc.omega_z;
        let wp = o.wp.unwrap_or(1.0);
        let pid = o.controller == Kind::Pid;
        let design_plant: NormalizedPlant =
            if pid { shifted_plant(&np, kd_n).map_err(design_err("--kd: shifted plant, 001 eq. 26"))? } else { np };
        let controller = |w: f64| -> Result<Pid2Dof, DesignError> {
            if pid {
                place_pid_shifted(&np, kd_n, tau_n, o.xi_star, w, wp, 0.0)
            } else {
                let g = place_pi(&np, o.xi_star, w)?;
                Ok(Pid2Dof::pi(g.kp, g.ki, wp))
            }
        };
        let om = omega_max(&design_plant, o.xi_star).map_err(design_err("admissible ω* range, 001 Sec. 3"))?;
        let (mut w, mut active) = match o.omega_star {
            Some(w) => {
                let wn = w / sc.omega_z;
                if wn > om.w_max {
                    return opt_err(
                        "--omega-star",
                        format!(
                            "{w} rad/s is above ω*_max = {} rad/s (set by {}, 001 Sec. 3); allowed: (0, {}]",
                            om.w_max * sc.omega_z,
                            limit_name(om.limit),
                            om.w_max * sc.omega_z
                        ),
                    );
                }
                (wn, "omega_star")
            }
            None => {
                let b = j1_argmax(&design_plant, o.xi_star, wp, o.mt, SCAN_POINTS)
                    .map_err(design_err("J1 argmax, 001 eq. 21"))?;
                (b.w_s, "J1")
            }
        };
        let t_of = |w: f64| -> Result<Tf, DesignError> { Ok(normalized_loops(&np, &controller(w)?)?.t) };
        let w_delta = match &f.uncertainty {
            Some(u) => {
                Some(sampled_omega_delta_max(om.w_max, u, sc.omega_z, t_of).map_err(design_err("ω_δmax, 001 eq. 24"))?)
            }
            None => None,
        };
        if let Some(wd) = w_delta {
            if wd <= 0.0 {
                return opt_err(
                    "uncertainty",
                    "no ω* > 0 satisfies ‖T δ‖∞ < 1 (001 eq. 24) on the file's uncertainty: no robust PI/PID of this family",
                );
            }
            if w > wd {
                w = wd;
                active = "omega_delta_max";
            }
        }
        let ctrl = controller(w).map_err(design_err(format!("placement at ω* = {} rad/s", w * sc.omega_z)))?;
        let loops = normalized_loops(&np, &ctrl).map_err(design_err("closed loops, 001 eqs. 13–14"))?;
        let e = j1_of(&loops.pl, o.mt).map_err(design_err("J1, 001 eq. 21"))?;
        let j2v = j2(&np, &ctrl).map_err(design_err("J2, 001 eq. 22"))?;
        c.stability = match loops.stability() {
            Ok(()) => "stable".into(),
            Err(v) => v.to_string(),
        };
        c.normalized = PhysicalGains { kp: ctrl.kp, ki: ctrl.ki, kd: ctrl.kd, td: if pid { ctrl.tau } else { 0.0 } };
        c.gains = PhysicalGains {
            kp: sc.kp(ctrl.kp),
            ki: sc.ki(ctrl.ki),
            kd: sc.kd(ctrl.kd),
            td: if pid { o.tau } else { 0.0 },
        };
        c.placement = Some(PlacementInfo {
            w_star: w * sc.omega_z,
            xi_star: o.xi_star,
            wp,
            wd: 0.0,
            w_max: om.w_max * sc.omega_z,
            w_max_limit: limit_name(om.limit),
            w_delta_max: w_delta.map(|x| x * sc.omega_z),
            active_bound: active,
            j1: e.j1.map(|x| x * sc.omega_z),
            j2: j2v,
            bandwidth: e.bandwidth.map(|x| x * sc.omega_z),
            peak: e.peak.gain,
            mt: o.mt,
            robust_norm: f.uncertainty.as_ref().map(|u| sampled_robust_norm(&loops.t, u, sc.omega_z)),
        });
        c.t = Some(loops.t);
        loops.pl
    };
    c.stable = c.stability == "stable";
    c.pl = Some(pl.clone());
    if c.stable {
        let (m, stop) = predict(&pl, wa, o.step)?;
        c.predicted = Some(m);
        c.stop_time = (stop / o.ts).ceil() * o.ts;
    }
    Ok(c)
}

/// The closed loop of `c` as a description `torsion simulate` runs:
///
/// ```text
///   ref (Step: step at t = 0) ─► ctrl.r;  ctrl (kind, Ts, gains[, u_min = −limit, u_max = limit]) ─► ctrl.u ─► plant.tau_m
///   plant (TwoMass: Jm, Jl, Ks, b, bm, bl) w_m ─► ctrl.y     (encoder: plant.phi_m ─► enc.phi, enc.w ─► ctrl.y)
/// ```
///
/// base step `Ts`, stop time `c.stop_time`; recorded `w_ref`, `w_m`, `w_l`, `tau` (and `w_meas`).
pub fn system_desc(c: &Commissioned) -> SystemDesc {
    let mut d = SystemDesc::new(c.ts);
    d.title = Some(format!("torsion design: {} loop", c.controller));
    d.stop_time = Some(c.stop_time);
    let inst = InstanceDesc::block;
    d.instances.push(inst("ref", "Step").with(&[("amplitude", c.step), ("t_step", 0.0)]));
    let g = &c.gains;
    let mut cp = vec![("Kp", g.kp), ("Ki", g.ki), ("Ts", c.ts)];
    match c.controller {
        Kind::Ip => {}
        Kind::Mip => cp.push(("Td", g.td)),
        Kind::Mipd => cp.extend([("Td", g.td), ("Kd", g.kd)]),
        Kind::Pi | Kind::Pid => {
            let p = c.placement.as_ref().map_or((1.0, 0.0), |p| (p.wp, p.wd));
            cp.push(("wp", p.0));
            if c.controller == Kind::Pid {
                cp.extend([("Kd", g.kd), ("tau", g.td), ("wd", p.1)]);
            }
        }
    }
    if let Some(l) = c.limit {
        cp.extend([("u_max", l), ("u_min", -l)]);
    }
    if let Some(m) = c.method {
        cp.push(("method", m as f64));
    }
    cp.sort_by(|a, b| a.0.cmp(b.0));
    d.instances.push(inst("ctrl", c.controller.block()).with(&cp));
    let p = &c.plant;
    d.instances.push(inst("plant", "TwoMass").with(&[
        ("Jl", p.jl),
        ("Jm", p.jm),
        ("Ks", p.ks),
        ("b", p.b),
        ("bl", p.bl),
        ("bm", p.bm),
    ]));
    let mut conns = vec![("ref.y", "ctrl.r"), ("ctrl.u", "plant.tau_m")];
    if let Some(ppr) = c.encoder {
        d.instances.push(inst("enc", "Encoder").with(&[("Ts", c.ts), ("ppr", ppr as f64)]));
        conns.extend([("plant.phi_m", "enc.phi"), ("enc.w", "ctrl.y")]);
    } else {
        conns.push(("plant.w_m", "ctrl.y"));
    }
    d.connections = conns.into_iter().map(|(a, b)| Connection { from: a.into(), to: b.into() }).collect();
    let mut rec = vec![("ref.y", "w_ref"), ("plant.w_m", "w_m"), ("plant.w_l", "w_l"), ("ctrl.u", "tau")];
    if c.encoder.is_some() {
        rec.push(("enc.w", "w_meas"));
    }
    d.recording.vars = rec.into_iter().map(|(p, a)| Record { path: p.into(), alias: a.into() }).collect();
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::BenchParams;
    use torsion_design::robust::omega_delta_max;
    use torsion_design::Poly;

    /// The plant of 001 Sec. 4 (r = 3, ξ_z = 0.005) in physical form, eq. 11: Jm = 1, Jl = k = 8, b = 0.08.
    fn sec4(uncertainty: Option<Uncertainty>) -> PlantFile {
        let params = PlantParams { jm: 1.0, jl: 8.0, ks: 8.0, b: 0.08, bm: 0.0, bl: 0.0 };
        PlantFile { params, uncertainty }
    }

    fn bench_file(p: &BenchParams) -> PlantFile {
        PlantFile { params: PlantParams { jm: p.jm, jl: p.jl, ks: p.ks, b: 0.0, bm: 0.0, bl: 0.0 }, uncertainty: None }
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn cra_gains_are_design_cra_of_the_000_bench_and_eq_23() {
        // 000 Sec. IV bench (m = 0, n = 5, q = 0.2751): eq. 23 K_p* = 5/(4√2), K_i* = 1/4.
        let p = BenchParams::paper(0, 5).unwrap();
        for (kind, ctrl) in [(Kind::Ip, Controller::Ip), (Kind::Mip, Controller::Mip), (Kind::Mipd, Controller::Mipd)] {
            let c = design(&bench_file(&p), &Options::new(kind)).unwrap();
            let want = crate::design::cra(&p, ctrl).unwrap().gains;
            let g = c.gains;
            for (a, b) in [(g.kp, want.kp), (g.ki, want.ki), (g.kd, want.kd), (g.td, want.td)] {
                assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-300), "{kind}: {g:?} vs {want}");
            }
            assert!(c.stable, "{kind}: {}", c.stability);
        }
        let c = design(&bench_file(&p), &Options::new(Kind::Ip)).unwrap();
        assert!((c.normalized.kp - 5.0 / (4.0 * 2f64.sqrt())).abs() < 1e-12 && (c.normalized.ki - 0.25).abs() < 1e-12);
    }

    #[test]
    fn pi_at_001_sec_4_is_the_j1_argmax_with_the_printed_gains() {
        // 001 Sec. 4: max J1 = 1.12 rad/s at ω* = 0.65, K_p = 6.41, K_i = 1.37 (printed to 2-3 digits;
        // the refined argmax here is ω* ≈ 0.675, docs/papers.md).
        let mut o = Options::new(Kind::Pi);
        o.wp = Some(1.0);
        let c = design(&sec4(None), &o).unwrap();
        let p = c.placement.as_ref().unwrap();
        let np = NormalizedPlant::new(3.0, 0.005).unwrap();
        let best = j1_argmax(&np, 1.0, 1.0, DEFAULT_M_T, SCAN_POINTS).unwrap();
        assert_eq!((c.gains.kp, c.gains.ki, p.w_star), (best.gains.kp, best.gains.ki, best.w_s), "Jm = ω_z = 1");
        assert!(rel(c.gains.kp, 6.41) < 0.01 && rel(c.gains.ki, 1.37) < 0.01, "{:?}", c.gains);
        assert!(rel(p.j1.unwrap(), 1.12) < 0.01 && p.active_bound == "J1" && p.w_delta_max.is_none(), "{p:?}");
        // PID of Sec. 4: K_d = 2, τ = 0.125, ω* = 1 → K_p = 9.89, K_i = 2.94 printed (computed 9.94, 2.96).
        let mut o = Options::new(Kind::Pid);
        (o.kd, o.tau, o.omega_star) = (2.0, 0.125, Some(1.0));
        let c = design(&sec4(None), &o).unwrap();
        let want = place_pid_shifted(&np, 2.0, 0.125, 1.0, 1.0, 1.0, 0.0).unwrap();
        assert_eq!((c.gains.kp, c.gains.ki, c.gains.kd, c.gains.td), (want.kp, want.ki, want.kd, want.tau));
        assert!(rel(c.gains.kp, 9.89) < 0.01 && rel(c.gains.ki, 2.94) < 0.01, "{:?}", c.gains);
    }

    #[test]
    fn physical_units_scale_by_jm_and_omega_z() {
        // The Sec. 4 plant with Jm = 2e-3 kg.m2 and ω_z = 50 rad/s: K_p = Jm ω_z K̂_p, K_i = Jm ω_z² K̂_i,
        // ω* = ω_z ω̂* (001 step 6), the normalized design unchanged.
        let (jm, wz): (f64, f64) = (2e-3, 50.0);
        let jl = 8.0 * jm;
        let ks = wz * wz * jl;
        let b = 2.0 * 0.005 * (ks * jl).sqrt();
        let f = PlantFile { params: PlantParams { jm, jl, ks, b, bm: 0.0, bl: 0.0 }, uncertainty: None };
        let mut o = Options::new(Kind::Pi);
        o.wp = Some(1.0);
        let c = design(&f, &o).unwrap();
        let n = design(&sec4(None), &o).unwrap();
        assert!(rel(c.gains.kp, jm * wz * n.gains.kp) < 1e-9 && rel(c.gains.ki, jm * wz * wz * n.gains.ki) < 1e-9);
        let (p, q) = (c.placement.unwrap(), n.placement.unwrap());
        assert!(rel(p.w_star, wz * q.w_star) < 1e-9 && rel(p.j1.unwrap(), wz * q.j1.unwrap()) < 1e-9);
        let (a, b) = (c.predicted.unwrap(), n.predicted.unwrap());
        assert!(rel(a.rise_time, b.rise_time / wz) < 1e-6 && (a.overshoot - b.overshoot).abs() < 1e-6);
    }

    /// `|δ(iω)|` of an unmodelled lag `P = P_n/(τ_s s + 1)`: `δ = −τ_s s/(τ_s s + 1)` (normalized time).
    fn lag(ts: f64, wz: f64) -> (Uncertainty, Tf) {
        let w: Vec<f64> = (0..2000).map(|k| wz * 10f64.powf(-3.0 + 6.0 * k as f64 / 1999.0)).collect();
        let delta = w.iter().map(|x| (ts * x / wz) / (1.0 + (ts * x / wz).powi(2)).sqrt()).collect();
        (Uncertainty { w, delta }, Tf::new(Poly::new(&[0.0, -ts]), Poly::new(&[1.0, ts])))
    }

    #[test]
    fn omega_delta_max_caps_the_j1_argmax_only_when_the_uncertainty_says_so() {
        let np = NormalizedPlant::new(3.0, 0.005).unwrap();
        let mut o = Options::new(Kind::Pi);
        o.wp = Some(1.0);
        // A large lag (τ_s = 10/ω_z): ω_δmax of the exact δ (torsion_design::robust) lies below the J1
        // argmax ≈ 0.675, so the cap is active and ω* = ω_δmax.
        let (u, d) = lag(10.0, 1.0);
        let exact = omega_delta_max(&np, 1.0, &d, SCAN_POINTS).unwrap();
        assert!(exact < 0.6, "the test needs an active cap: {exact}");
        let c = design(&sec4(Some(u)), &o).unwrap();
        let p = c.placement.unwrap();
        assert_eq!(p.active_bound, "omega_delta_max");
        assert_eq!(p.w_star, p.w_delta_max.unwrap());
        assert!(rel(p.w_star, exact) < 0.01, "sampled {} vs exact {exact}", p.w_star);
        assert!(p.robust_norm.unwrap() < 1.0 + 1e-6);
        // A small lag (τ_s = 0.01): ω_δmax is above the argmax, the cap is inactive.
        let (u, d) = lag(0.01, 1.0);
        let exact = omega_delta_max(&np, 1.0, &d, SCAN_POINTS).unwrap();
        let c = design(&sec4(Some(u)), &o).unwrap();
        let p = c.placement.unwrap();
        assert_eq!(p.active_bound, "J1");
        assert!(p.w_delta_max.unwrap() > p.w_star && rel(p.w_delta_max.unwrap(), exact) < 0.01, "{p:?} vs {exact}");
        // A given ω* above ω_δmax is capped too.
        let (u, _) = lag(10.0, 1.0);
        o.omega_star = Some(0.9);
        let p = design(&sec4(Some(u)), &o).unwrap().placement.unwrap();
        assert_eq!(p.active_bound, "omega_delta_max");
    }

    #[test]
    fn bad_plant_files_and_options_name_the_json_path_or_option() {
        let e = |t: &str| PlantFile::parse(t).unwrap_err().to_string();
        assert!(e(r#"{"kind": "TwoMass"}"#).contains("params: missing"));
        assert!(e(r#"{"params": {"Jl": 1, "Ks": 1}}"#).contains("params.Jm: missing"));
        assert!(
            e(r#"{"params": {"Jm": -1, "Jl": 1, "Ks": 1}}"#).contains("params.Jm: -1 is out of range; allowed: > 0")
        );
        assert!(e(r#"{"params": {"Jm": 1, "Jl": 1, "Ks": 1, "b": -0.1}}"#).contains("params.b: -0.1"));
        assert!(e(r#"{"params": {"Jm": 1, "Jl": "x", "Ks": 1}}"#).contains("params.Jl: \"x\" is not a finite number"));
        assert!(e(r#"{"params": {"Jm": 1, "Jl": 1, "Ks": 1}, "uncertainty": {"w": [1, 0.5], "delta": [0, 0]}}"#)
            .contains("uncertainty.w[1]"));
        assert!(e(r#"{"params": {"Jm": 1, "Jl": 1, "Ks": 1}, "uncertainty": {"w": [1], "delta": []}}"#)
            .contains("uncertainty: w has 1 and delta 0 points"));
        assert!(e("[1]").contains("$: must be an object"));
        let extra = r#"{"kind": "TwoMass", "params": {"Jm": 1, "Jl": 8, "Ks": 8, "b": 0.08}, "wr": 3, "fit": {"band": [1, 2]}}"#;
        assert_eq!(PlantFile::parse(extra).unwrap(), sec4(None), "identify's extra keys are ignored");
        assert!("PIDD".parse::<Kind>().unwrap_err().to_string().contains("--controller: 'PIDD' is unknown"));
        assert_eq!("m-ipd".parse::<Kind>().unwrap(), Kind::Mipd);
        let msg = design(&sec4(None), &Options::new(Kind::Pi)).unwrap_err().to_string();
        assert!(msg.contains("--controller: PI needs a way to choose ω*") && msg.contains("--omega-star"), "{msg}");
        let mut o = Options::new(Kind::Pi);
        o.omega_star = Some(5.0);
        let msg = design(&sec4(None), &o).unwrap_err().to_string();
        assert!(msg.contains("--omega-star: 5 rad/s is above ω*_max = 1 rad/s"), "{msg}");
        let mut o = Options::new(Kind::Ip);
        o.kd = 1.0;
        assert!(design(&sec4(None), &o).unwrap_err().to_string().contains("--kd: is for --controller PID"));
        // The undamped bench has ξ_z = 0, outside the 001 normalization (0 < ξ_z < 1).
        let p = BenchParams::paper(0, 5).unwrap();
        let mut o = Options::new(Kind::Pi);
        o.omega_star = Some(5.0);
        let msg = design(&bench_file(&p), &o).unwrap_err().to_string();
        assert!(msg.contains("xi_z"), "{msg}");
    }

    #[test]
    fn the_system_description_is_the_designed_loop() {
        let p = BenchParams::paper(0, 5).unwrap();
        let mut o = Options::new(Kind::Mipd);
        (o.limit, o.encoder, o.method) = (Some(3.84), Some(8000), Some(1));
        let c = design(&bench_file(&p), &o).unwrap();
        let d = system_desc(&c);
        d.check().unwrap();
        let ctrl = d.instances.iter().find(|i| i.name == "ctrl").unwrap();
        for (n, v) in [("Kp", c.gains.kp), ("Ki", c.gains.ki), ("Kd", c.gains.kd), ("Td", c.gains.td), ("u_max", 3.84)]
        {
            assert_eq!(ctrl.params.get(n), Some(v), "{n}");
        }
        assert_eq!(ctrl.params.get("method"), Some(1.0));
        assert!(d.connections.iter().any(|k| k.from == "enc.w" && k.to == "ctrl.y"));
        assert_eq!(d.stop_time, Some(c.stop_time));
    }
}
