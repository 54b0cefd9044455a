//! Time sources, `y = f(t)`:
//!
//! ```text
//! Constant:  y = value
//! Step:      y = y0 for t < t_step − 1e-12 max(1, |t_step|),  y0 + amplitude after
//! Ramp:      y = y0 + slope (min(max(t, t_start), t_end) − t_start)
//! Sine:      y = offset + amplitude sin(2π freq t + phase)
//! ```

use crate::Math;
use core::f64::consts::TAU;

/// Relative tolerance of the step instant against round-off of `t`.
pub const STEP_TIME_TOL: f64 = 1e-12;

/// `Step` parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Step instant (s); the new value holds at `t_step`.
    pub t_step: f64,
    /// Value before the step.
    pub y0: f64,
    /// Height of the step.
    pub amplitude: f64,
}

impl Step {
    /// Whether `t` counts as at or after the step (with the round-off tolerance).
    #[inline]
    pub fn after(&self, t: f64) -> bool {
        t >= self.t_step - STEP_TIME_TOL * self.t_step.abs().max(1.0)
    }
    /// The output at time `t` (s).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        if self.after(t) {
            self.y0 + self.amplitude
        } else {
            self.y0
        }
    }
}

/// `Ramp` parameters (`t_end ≥ t_start`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramp {
    /// Start of the ramp (s).
    pub t_start: f64,
    /// Slope (output unit per second).
    pub slope: f64,
    /// Value before `t_start`.
    pub y0: f64,
    /// End of the ramp (s).
    pub t_end: f64,
}

impl Ramp {
    /// The output at time `t` (s).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.y0 + self.slope * (t.clamp(self.t_start, self.t_end) - self.t_start)
    }
}

/// `Sine` parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sine {
    /// Amplitude.
    pub amplitude: f64,
    /// Frequency (Hz).
    pub freq: f64,
    /// Phase at `t = 0` (rad).
    pub phase: f64,
    /// Mean value.
    pub offset: f64,
}

impl Sine {
    /// The output at time `t` (s).
    #[inline]
    pub fn value<M: Math>(&self, t: f64) -> f64 {
        self.offset + self.amplitude * M::sin(TAU * self.freq * t + self.phase)
    }
}
