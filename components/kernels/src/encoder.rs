//! `Encoder`: incremental encoder sampled at `Ts`.
//!
//! ```text
//! counts_k = floor(φ(t_k) ppr / 2π)                       (edge-snapped, crate::snap)
//! phi_meas = counts_k 2π / ppr
//! w        = (counts_k − counts_{k−1}) 2π / (ppr Ts)
//! ```
//!
//! The kernel holds the counting and the reading; which two counts form a reading (feedthrough,
//! latched, stale input under Jacobi coupling) is the block's timing (see
//! `torsion_blocks::signal::encoder`). For a controller sampled in firmware: [`State::sample`]
//! once per `Ts` gives the reading of the current count.

use crate::{snap, Math};
use core::f64::consts::TAU;

/// Parameters.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Params {
    /// Sample time `Ts` (s).
    pub ts: f64,
    /// Counts per revolution (×1).
    pub ppr: f64,
}

/// A reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// Counter value.
    pub counts: f64,
    /// Measured angle (rad).
    pub phi_meas: f64,
    /// Difference-quotient speed (rad/s).
    pub w: f64,
}

/// Counter value `floor(φ ppr/2π)` with edge snapping.
#[inline]
pub fn count<M: Math>(phi: f64, ppr: f64) -> f64 {
    M::floor(snap::<M>(phi * ppr / TAU, 1.0))
}

/// The reading of count `c` after the previous count `c1`.
#[inline]
pub fn reading(p: &Params, c: f64, c1: f64) -> Reading {
    Reading { counts: c, phi_meas: c * TAU / p.ppr, w: (c - c1) * TAU / (p.ppr * p.ts) }
}

/// The count of the previous sample (for a plain sampled encoder).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct State {
    /// `counts_{k−1}`.
    pub prev: f64,
}

impl State {
    /// State whose first reading has speed 0 for the initial angle `phi0`.
    #[inline]
    pub fn new<M: Math>(p: &Params, phi0: f64) -> Self {
        State { prev: count::<M>(phi0, p.ppr) }
    }
    /// One sample at angle `phi`: the reading of its count, which becomes the previous count.
    #[inline]
    pub fn sample<M: Math>(&mut self, p: &Params, phi: f64) -> Reading {
        let c = count::<M>(phi, p.ppr);
        let r = reading(p, c, self.prev);
        self.prev = c;
        r
    }
}
