//! Parameters of the torsion test bench of paper 000 (Sec. IV, Fig. 12, Tables II–III).
//!
//! # The bench
//! A drive servomotor (rotor inertia `Jm0`) drives, through a gear `1:2`
//! (`Ng = 2`, the motor turns twice as fast), the drive side (basic inertia `Jm1`
//! plus `m ∈ 0..=2` drive flywheels `Jm2` each); a long torsional shaft (stiffness
//! `Ks` by diameter, Table II) joins it to the load side (basic inertia `Jl0`,
//! including the load servomotor, plus `n ∈ 0..=5` load flywheels `Jl2` each).
//! Torque limit ±3.84 N·m, encoders 8000 pulses/rev, sample time 1 ms.
//!
//! # Referral to the motor side
//! Everything is referred to the motor shaft: a gear-output-side angle `φ_o`
//! becomes `Ng φ_o`, so an output-side inertia `J_o` becomes `J_o/Ng²` and an
//! output-side stiffness `K_o` becomes `K_o/Ng²` (same kinetic and elastic
//! energy). With 000 eqs. 47–48:
//!
//! ```text
//! j_drive = (Jm1 + m Jm2)/Ng²
//! jm      = Jm0 + j_drive                 (eq. 47)
//! jl      = (Jl0 + n Jl2)/Ng²             (eq. 48)
//! ks      = Ks/Ng²                        (shaft on the gear output side, with both flywheel sets)
//! q       = jm/(jm + jl)                  (eq. 5)
//! ω_a     = √(ks/jl) = √(Ks/(Jl0 + n Jl2))   (eq. 3: the gear cancels)
//! ω_r     = √(ks (1/jm + 1/jl)) = ω_a/√q  (eq. 2)
//! ```
//!
//! The paper gives eqs. 47–48 for the inertias but does not say how `Ks` enters;
//! the consistent referral above makes `ω_a` the physical load-side frequency
//! `√(Ks/Jl_physical)`. Using the Table II value unreferred against the referred
//! inertias would make both `ω_a` and `ω_r` larger by `Ng = 2`. Speeds and angles
//! of the referred model are motor-side quantities; the physical load speed is
//! `w_l/Ng`. The load encoder sits on the load side, so its speed quantum
//! `2π/(ppr Ts) = 0.7854 rad/s` (000 Sec. IV) is `Ng·0.7854 = 1.5708 rad/s` in
//! referred units; the motor encoder's quantum is 0.7854 rad/s as is.
//!
//! # The three cases of 000 Sec. IV (4 mm shaft, ks = 0.6126 N·m/rad)
//!
//! | (m, n) | jm [kg·m²]  | jl [kg·m²]  | q      | ω_a [rad/s] | ω_r [rad/s] | Fig.      |
//! |--------|-------------|-------------|--------|-------------|-------------|-----------|
//! | (0, 5) | 2.18693e-3  | 5.76130e-3  | 0.2751 | 10.312      | 19.658      | 13        |
//! | (2, 1) | 4.01558e-3  | 1.97350e-3  | 0.6705 | 17.619      | 21.517      | 14 (c, d) |
//! | (2, 0) | 4.01558e-3  | 1.02655e-3  | 0.7964 | 24.429      | 27.374      | 14 (a, b), 15 |
//!
//! `(0, 5)` and `(2, 0)` are the extremes of `q` over all `(m, n)` (000 Sec. IV:
//! "from 0.2751 to 0.7964"). For the other shafts `ω_a`, `ω_r` scale with `√Ks`.
//!
//! # Split layout (for the co-simulated gear backlash of 000 Fig. 15)
//! `rotor Jm0 — Backlash (Km, cm, alpha) — drive side j_drive — Shaft ks — load jl`,
//! all referred to the motor side ([`SplitLayout`]). The gear mesh is not
//! characterized in the paper; [`SplitLayout::new`] suggests `Km = 100 ks`: the
//! mesh then deflects 1 % of the shaft for the same torque, so the two-mass
//! parameters (`jm = Jm0 + j_drive`) stay valid when the gear is engaged, and the
//! mesh mode `ω_g = √(Km (1/Jm0 + 1/j_drive))` (≈ 335–366 rad/s for the 4 mm
//! shaft) lies more than a decade above `ω_r` and above the controller bandwidth.
//! The explicit co-simulation coupling adds the numerical damping ratio
//! `≈ −ω_g h/4` to the mesh mode (stable iff `ω_g h < 4 ζ_g`): at `h` = 1 ms
//! (`ω_g h ≈ 0.37`) it is barely stable and nearly undamped, so the split layout
//! needs a base step of 0.1 ms or less (and smaller for a stiffer mesh). The suggested mesh damping is
//! `cm = 2 ζ_g ω_g J_g` with `ζ_g = 0.1` and `J_g = Jm0 j_drive/(Jm0 + j_drive)`.
//! A backlash angle measured on the gear output side is `Ng` times larger when
//! referred to the motor side.

use thiserror::Error;
use torsion_design::TwoMass as TwoMassParams;

/// Gear ratio (motor speed / gear output speed), 000 Sec. IV.
pub const NG: f64 = 2.0;
/// Drive servomotor rotor inertia `Jm0` (kg.m2) (Table III).
pub const JM0: f64 = 6.5338e-4;
/// Drive side basic inertia `Jm1` (kg.m2) (Table III).
pub const JM1: f64 = 6.1342e-3;
/// Inertia of each drive flywheel `Jm2` (kg.m2) (Table III).
pub const JM2: f64 = 3.6573e-3;
/// Load side basic inertia `Jl0`, including the load servomotor (kg.m2) (Table III).
pub const JL0: f64 = 4.1062e-3;
/// Inertia of each load flywheel `Jl2` (kg.m2) (Table III).
pub const JL2: f64 = 3.7878e-3;
/// Number of drive flywheels available.
pub const M_MAX: i64 = 2;
/// Number of load flywheels available.
pub const N_MAX: i64 = 5;
/// Shaft stiffness by diameter, (mm, N.m/rad), gear output side (Table II).
pub const SHAFTS: [(i64, f64); 5] = [(4, 2.4504), (8, 39.207), (12, 198.49), (16, 627.31), (20, 1531.5)];
/// Servomotor torque limit (N.m) (000 Sec. IV).
pub const TORQUE_LIMIT: f64 = 3.84;
/// Encoder pulses per revolution (000 Sec. IV).
pub const PPR: u32 = 8000;
/// Sample time of the experiments (s) (000 Sec. IV).
pub const TS: f64 = 1e-3;
/// The (m, n) flywheel cases of 000 Figs. 13–15 (used with the 4 mm shaft).
pub const PAPER_CASES: [(i64, i64); 3] = [(0, 5), (2, 1), (2, 0)];
/// Suggested gear mesh stiffness relative to the referred shaft stiffness.
pub const MESH_STIFFNESS_FACTOR: f64 = 100.0;
/// Suggested damping ratio of the gear mesh mode.
pub const MESH_DAMPING_RATIO: f64 = 0.1;

/// Invalid bench configuration.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BenchError {
    /// The number of drive flywheels `m` (given) is not 0, 1 or 2.
    #[error("number of drive flywheels m = {0} is out of range: allowed 0, 1 or 2")]
    DriveFlywheels(i64),
    /// The number of load flywheels `n` (given) is not in 0..=5.
    #[error("number of load flywheels n = {0} is out of range: allowed 0, 1, 2, 3, 4 or 5")]
    LoadFlywheels(i64),
    /// No Table II shaft has the given diameter (mm).
    #[error("no shaft of diameter {0} mm: allowed 4, 8, 12, 16 or 20 mm (000 Table II)")]
    ShaftDiameter(i64),
}

/// The emulated two-mass system of the bench, referred to the motor side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchParams {
    /// Number of drive flywheels `m` (0..=2).
    pub m: i64,
    /// Number of load flywheels `n` (0..=5).
    pub n: i64,
    /// Shaft diameter (mm), one of Table II.
    pub shaft_mm: i64,
    /// Rotor inertia `Jm0` (kg.m2).
    pub jm0: f64,
    /// Drive side `(Jm1 + m Jm2)/Ng²` (kg.m2).
    pub j_drive: f64,
    /// Motor-side inertia, eq. 47 (kg.m2).
    pub jm: f64,
    /// Load-side inertia, eq. 48 (kg.m2).
    pub jl: f64,
    /// Shaft stiffness referred to the motor side `Ks/Ng²` (N.m/rad).
    pub ks: f64,
    /// Table II stiffness on the gear output side (N.m/rad).
    pub ks_physical: f64,
    /// Inertia ratio, eq. 5 (dimensionless): [`TwoMassParams::q`] of [`BenchParams::plant`].
    pub q: f64,
    /// Antiresonance, eq. 3 (rad/s): [`TwoMassParams::wa`].
    pub wa: f64,
    /// Resonance, eq. 2 (rad/s): [`TwoMassParams::wr`].
    pub wr: f64,
    /// Gear ratio `Ng` (motor speed / gear output speed).
    pub ng: f64,
    /// Motor torque limit (N.m).
    pub torque_limit: f64,
    /// Encoder pulses per revolution.
    pub ppr: u32,
    /// Sample time (s).
    pub ts: f64,
}

/// Parameters of the split layout `rotor — Backlash — drive — Shaft — load`,
/// all referred to the motor side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitLayout {
    /// Rotor `Jm0` (kg.m2) (Inertia `J`).
    pub j_rotor: f64,
    /// Drive side `(Jm1 + m Jm2)/Ng²` (kg.m2) (Inertia `J`).
    pub j_drive: f64,
    /// Load side `jl` (kg.m2) (Inertia `J`).
    pub j_load: f64,
    /// Shaft `Ks/Ng²` (N.m/rad) (Shaft `Ks`; its `b` = 0 as in the ideal model).
    pub ks: f64,
    /// Suggested gear mesh stiffness `100 ks` (N.m/rad) (Backlash `Km`).
    pub km: f64,
    /// Suggested gear mesh damping (N.m.s/rad) (Backlash `cm`).
    pub cm: f64,
    /// Mesh mode `√(Km (1/Jm0 + 1/j_drive))` (rad/s).
    pub w_mesh: f64,
}

impl BenchParams {
    /// Bench with `m` drive flywheels (0..=2), `n` load flywheels (0..=5) and the
    /// shaft of diameter `shaft_mm` (4, 8, 12, 16 or 20).
    pub fn new(m: i64, n: i64, shaft_mm: i64) -> Result<Self, BenchError> {
        if !(0..=M_MAX).contains(&m) {
            return Err(BenchError::DriveFlywheels(m));
        }
        if !(0..=N_MAX).contains(&n) {
            return Err(BenchError::LoadFlywheels(n));
        }
        let ks_physical =
            SHAFTS.iter().find(|(d, _)| *d == shaft_mm).map(|(_, k)| *k).ok_or(BenchError::ShaftDiameter(shaft_mm))?;
        let ng2 = NG * NG;
        let j_drive = (JM1 + m as f64 * JM2) / ng2;
        let jm = JM0 + j_drive;
        let jl = (JL0 + n as f64 * JL2) / ng2;
        let ks = ks_physical / ng2;
        let plant = TwoMassParams { jm, jl, ks, b: 0.0 };
        Ok(BenchParams {
            m,
            n,
            shaft_mm,
            jm0: JM0,
            j_drive,
            jm,
            jl,
            ks,
            ks_physical,
            q: plant.q(),
            wa: plant.wa(),
            wr: plant.wr(),
            ng: NG,
            torque_limit: TORQUE_LIMIT,
            ppr: PPR,
            ts: TS,
        })
    }

    /// The paper's configuration: 4 mm shaft (000 Sec. IV).
    pub fn paper(m: i64, n: i64) -> Result<Self, BenchError> {
        Self::new(m, n, 4)
    }

    /// Physical load-side inertia `Jl0 + n Jl2` (kg.m2).
    pub fn jl_physical(&self) -> f64 {
        self.jl * self.ng * self.ng
    }

    /// Encoder speed quantum `2π/(ppr Ts)` of either encoder on its own shaft (rad/s).
    pub fn speed_quantum(&self) -> f64 {
        std::f64::consts::TAU / (self.ppr as f64 * self.ts)
    }

    /// The referred two-mass plant `(Jm, Jl, Ks)` of eqs. 47–48 without damping, as the design math takes it.
    pub fn plant(&self) -> TwoMassParams {
        TwoMassParams { jm: self.jm, jl: self.jl, ks: self.ks, b: 0.0 }
    }

    /// Parameters of a `TwoMass` instance (ideal model: no damping, no friction).
    pub fn two_mass_params(&self) -> Vec<(&'static str, f64)> {
        vec![("Jm", self.jm), ("Jl", self.jl), ("Ks", self.ks), ("b", 0.0), ("bm", 0.0), ("bl", 0.0)]
    }

    /// Parameters of the split layout with the suggested gear mesh.
    pub fn split_layout(&self) -> SplitLayout {
        SplitLayout::new(self.jm0, self.j_drive, self.jl, self.ks)
    }
}

impl SplitLayout {
    /// Split layout with the suggested mesh: `Km = 100 ks`, `cm = 2·0.1·ω_g·J_g`.
    pub fn new(j_rotor: f64, j_drive: f64, j_load: f64, ks: f64) -> Self {
        let km = MESH_STIFFNESS_FACTOR * ks;
        let w_mesh = (km * (1.0 / j_rotor + 1.0 / j_drive)).sqrt();
        let j_g = j_rotor * j_drive / (j_rotor + j_drive);
        SplitLayout { j_rotor, j_drive, j_load, ks, km, cm: 2.0 * MESH_DAMPING_RATIO * w_mesh * j_g, w_mesh }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registry::{instantiate, Args};

    #[test]
    fn paper_cases_give_the_printed_inertia_ratios() {
        // 000 Sec. IV, Figs. 13–14: q = 0.2751 (m = 0, n = 5), 0.6705 (2, 1), 0.7964 (2, 0).
        for ((m, n), q) in PAPER_CASES.into_iter().zip([0.2751, 0.6705, 0.7964]) {
            let p = BenchParams::paper(m, n).unwrap();
            assert!((p.q - q).abs() < 5e-5, "(m, n) = ({m}, {n}): q = {}", p.q);
            assert!((p.jm - (JM0 + (JM1 + m as f64 * JM2) / 4.0)).abs() < 1e-18, "eq. 47");
            assert!((p.jl - (JL0 + n as f64 * JL2) / 4.0).abs() < 1e-18, "eq. 48");
        }
    }

    #[test]
    fn the_paper_cases_are_the_extremes_of_q() {
        // 000 Sec. IV: "the range of inertia ratio q that can be emulated is from 0.2751 to 0.7964".
        let qs: Vec<f64> =
            (0..=M_MAX).flat_map(|m| (0..=N_MAX).map(move |n| BenchParams::paper(m, n).unwrap().q)).collect();
        let (lo, hi) = qs.iter().fold((1.0f64, 0.0f64), |(l, h), &q| (l.min(q), h.max(q)));
        assert_eq!(lo, BenchParams::paper(0, 5).unwrap().q);
        assert_eq!(hi, BenchParams::paper(2, 0).unwrap().q);
    }

    #[test]
    fn referral_cancels_the_gear_in_omega_a_and_omega_r_follows_from_q() {
        for &(d, k) in &SHAFTS {
            for (m, n) in PAPER_CASES {
                let p = BenchParams::new(m, n, d).unwrap();
                // eq. 3 with physical load-side quantities
                let wa_phys = (k / (JL0 + n as f64 * JL2)).sqrt();
                assert!((p.wa - wa_phys).abs() < 1e-12 * wa_phys);
                // eq. 2 with eq. 5: ω_r² = ks (jm + jl)/(jm jl) = ω_a²/q
                assert!((p.wr - p.wa / p.q.sqrt()).abs() < 1e-12 * p.wr);
                // an unreferred Ks against referred inertias would give 2 ω_a
                assert!(((k / p.jl).sqrt() - 2.0 * p.wa).abs() < 1e-12 * p.wa);
                assert!((p.jl_physical() - (JL0 + n as f64 * JL2)).abs() < 1e-18);
            }
        }
    }

    #[test]
    fn encoder_quantum_and_limits_are_the_papers() {
        let p = BenchParams::paper(0, 5).unwrap();
        // 000 Sec. IV: 8000 pulses/rev, 1 ms, "coarse quantization ±0.7854 rad/s"
        // (2π/(8000·1e-3) = π/4)
        assert_eq!(format!("{:.4}", p.speed_quantum()), "0.7854");
        assert!((p.speed_quantum() - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        assert_eq!((p.torque_limit, p.ppr, p.ts, p.ng), (3.84, 8000, 1e-3, 2.0));
    }

    #[test]
    fn bad_configurations_name_the_value_and_the_allowed_ones() {
        let e = BenchParams::new(3, 0, 4).unwrap_err();
        assert_eq!(e, BenchError::DriveFlywheels(3));
        assert!(e.to_string().contains("m = 3") && e.to_string().contains("0, 1 or 2"), "{e}");
        assert!(BenchParams::new(-1, 0, 4).is_err());
        let e = BenchParams::new(0, 6, 4).unwrap_err().to_string();
        assert!(e.contains("n = 6") && e.contains("5"), "{e}");
        assert!(BenchParams::new(0, -2, 4).is_err());
        let e = BenchParams::new(0, 0, 5).unwrap_err().to_string();
        assert!(e.contains("5 mm") && e.contains("4, 8, 12, 16 or 20"), "{e}");
    }

    #[test]
    fn two_mass_params_build_a_plant_with_the_bench_frequencies() {
        let p = BenchParams::paper(2, 1).unwrap();
        let mut inst = instantiate("bench", "TwoMass", &Args::new(), &p.two_mass_params()).unwrap();
        inst.initialize(0.0).unwrap();
        assert!((inst.get("w_a").unwrap() - p.wa).abs() < 1e-12 * p.wa);
        assert!((inst.get("w_r").unwrap() - p.wr).abs() < 1e-12 * p.wr);
    }

    #[test]
    fn split_layout_adds_up_to_the_two_mass_model_with_a_stiff_mesh() {
        for (m, n) in PAPER_CASES {
            let p = BenchParams::paper(m, n).unwrap();
            let s = p.split_layout();
            assert!((s.j_rotor + s.j_drive - p.jm).abs() < 1e-18, "eq. 47 split");
            assert_eq!((s.j_load, s.ks), (p.jl, p.ks));
            assert!(s.km >= 100.0 * s.ks);
            assert!(s.w_mesh > 10.0 * p.wr && s.w_mesh * p.ts < 0.5, "w_mesh = {}", s.w_mesh);
            let jg = s.j_rotor * s.j_drive / (s.j_rotor + s.j_drive);
            assert!((s.cm / (2.0 * s.w_mesh * jg) - MESH_DAMPING_RATIO).abs() < 1e-12);
        }
    }
}
