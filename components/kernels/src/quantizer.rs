//! `Quantizer`: `y = offset + q R((u − offset)/q)`, the argument snapped to the nearest multiple of
//! ½ within `1e-9·max(1, |·|)` first ([`crate::snap`]).

use crate::{snap, Math};

/// The rounding rule `R`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Rounding {
    /// Mode 0: round half away from zero.
    HalfAway,
    /// Mode 1: floor.
    Floor,
    /// Mode 2: truncate toward zero.
    Truncate,
    /// Mode 3: round half to even.
    HalfEven,
}

impl Rounding {
    /// The rule of integer code `mode` (0..=3), `None` for any other value.
    pub fn from_mode(mode: f64) -> Option<Rounding> {
        match mode {
            0.0 => Some(Rounding::HalfAway),
            1.0 => Some(Rounding::Floor),
            2.0 => Some(Rounding::Truncate),
            3.0 => Some(Rounding::HalfEven),
            _ => None,
        }
    }
    /// Apply the rule to `x`.
    #[inline]
    pub fn apply<M: Math>(self, x: f64) -> f64 {
        match self {
            Rounding::HalfAway => M::round(x),
            Rounding::Floor => M::floor(x),
            Rounding::Truncate => M::trunc(x),
            Rounding::HalfEven => M::round_ties_even(x),
        }
    }
}

/// Parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Step `q` (> 0).
    pub q: f64,
    /// Level offset.
    pub offset: f64,
    /// Rounding rule.
    pub rule: Rounding,
}

/// `offset + q R((u − offset)/q)`.
#[inline]
pub fn quantize<M: Math>(p: &Params, u: f64) -> f64 {
    p.offset + p.q * p.rule.apply::<M>(snap::<M>((u - p.offset) / p.q, 0.5))
}
