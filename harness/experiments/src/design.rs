//! The design step of the papers' experiments: the characteristic-ratio design of 000 at the
//! bench's inertia ratio, in physical units.
//!
//! ```text
//!   q = Jm/(Jm + Jl)  ─► Controller::design(q)  (IP eq. 23, m-IP eq. 41, m-IPD Sec. III-C)  ─► K*  (normalized)
//!   K* ─► Gains::denormalize(Jm, ω_a, q)  (eqs. 7–10)  ─► K  (N.m.s/rad, N.m/rad, N.m.s²/rad, s)
//! ```
//!
//! The gains a controller does not have are 0 in both (the design sets only its own).

use crate::bench::BenchParams;
use torsion_design::{Controller, Design, DesignError, Gains};

/// A CRA design of the bench's loop: the design itself and its physical gains.
#[derive(Debug, Clone, PartialEq)]
pub struct Designed {
    /// The selected design (normalized gains in `design.gains`, `τ`, the ratios, the candidates).
    pub design: Design,
    /// The physical gains (000 eqs. 7–10) for the bench's `jm`, `ω_a`, `q`.
    pub gains: Gains,
}

impl Designed {
    /// The normalized (starred) gains of the design.
    pub fn normalized(&self) -> Gains {
        self.design.gains
    }
}

/// `controller` designed for the bench `p` at its `q` (module doc); the error of the design
/// or of the denormalization as it is.
pub fn cra(p: &BenchParams, controller: Controller) -> Result<Designed, DesignError> {
    let design = controller.design(p.q)?;
    let gains = design.gains.denormalize(p.jm, p.wa, p.q)?;
    Ok(Designed { design, gains })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ip_design_of_bench_0_5_is_eq_23_in_physical_units_by_eqs_7_8() {
        // 000 eq. 23 at q = 0.2751: K_p* = 5/(4√2), K_i* = 1/4; eqs. 7–8: K_p = K_p* Jm ω_a/q, K_i = K_i* Jm ω_a²/q.
        let p = BenchParams::paper(0, 5).unwrap();
        let d = cra(&p, Controller::Ip).unwrap();
        let n = d.normalized();
        assert!((n.kp - 5.0 / (4.0 * 2f64.sqrt())).abs() < 1e-12 && (n.ki - 0.25).abs() < 1e-12, "{n}");
        let k = p.jm / p.q;
        assert!((d.gains.kp - n.kp * k * p.wa).abs() < 1e-15 && (d.gains.ki - n.ki * k * p.wa * p.wa).abs() < 1e-14);
        assert_eq!((d.gains.kd, d.gains.td), (0.0, 0.0), "IP has neither K_d nor T_d");
        // m-IP (eq. 41) has T_d = T_d*/ω_a (eq. 10) and no K_d
        let m = cra(&p, Controller::Mip).unwrap();
        assert!(m.gains.td > 0.0 && (m.gains.td - m.normalized().td / p.wa).abs() < 1e-15, "{}", m.gains);
        assert_eq!(m.gains.kd, 0.0);
    }
}
