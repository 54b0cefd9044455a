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
