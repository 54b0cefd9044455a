//! Time sources: `Constant`, `Step`, `Ramp`, `Sine`.
//!
//! A source has no inputs and no state; its single output `y` (continuous
//! variability, generic unit) is a function of time `f(t)`:
//!
//! ```text
//! Constant:  y = value
//! Step:      y = y0                     for t <  t_step
//!            y = y0 + amplitude         for t >= t_step   (the value AT t_step is the new one)
//! Ramp:      y = y0 + slope · (min(max(t, t_start), t_end) − t_start)
//!            (y0 before t_start, held at y0 + slope·(t_end − t_start) after t_end)
//! Sine:      y = offset + amplitude · sin(2π · freq · t + phase)       freq in Hz, phase in rad
//! ```
//!
//! Evaluation: `initialize(t0)` writes `f(t0)`, `evaluate(t)` writes `f(t)` and
//! `do_step(t, h)` writes `f(t + h)`, so the output is right at a communication
//! point whichever of them the caller used last. Signals are evaluated at
//! communication points only (a step between two points appears at the next
//! point; no zero-crossing location).
//!
//! Round-off at the step: the caller forms `t` as `k·h` or by summing `h`, which
//! can land just below the intended instant (`3 × 0.3 = 0.8999999999999999`,
//! ten sums of `0.1` give `0.9999999999999999`). The step therefore counts `t`
//! as after the step when `t ≥ t_step − 1e-12·max(1, |t_step|)`.
//!
//! All parameters are tunable (a retune changes `f` from the next evaluation on;
//! there is no state to keep consistent). `Ramp.t_end` defaults to
//! `f64::MAX` (no end; parameters must be finite) and must satisfy
//! `t_end ≥ t_start`; `Sine.freq ≥ 0`.

use std::sync::LazyLock;
use torsion_core::{restore_into, Block, BlockError, BlockSpec, VarSpec};
use torsion_kernels::{sources as kernel, StdMath};

/// Relative tolerance of the step instant against round-off of `t`.
pub use torsion_kernels::sources::STEP_TIME_TOL;

/// Block glue shared by the stateless time sources: `Self::Y` is written with
/// `self.value(t)` at `t0`, at `t` (evaluate) and at `t + h` (do_step).
macro_rules! time_source {
    ($ty:ident, $spec:ident) => {
        impl Default for $ty {
            fn default() -> Self {
                Self::new()
            }
        }
        impl Block for $ty {
            fn spec(&self) -> &BlockSpec {
                &$spec
            }
            fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
                self.load(v)
            }
            fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
                v[Self::Y] = self.value(t0);
                Ok(())
            }
            fn evaluate(&mut self, t: f64, v: &mut [f64]) -> Result<(), BlockError> {
                v[Self::Y] = self.value(t);
                Ok(())
            }
            fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
                v[Self::Y] = self.value(t + h);
                Ok(())
            }
            fn state(&mut self, _out: &mut Vec<f64>) -> Result<(), BlockError> {
                Ok(())
            }
            fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
                restore_into(&mut [], s)
            }
        }
    };
}

/// `y = value`.
#[derive(Debug, Clone)]
pub struct Constant {
    value: f64,
}

impl Constant {
    value_refs! {
        /// Parameter `value` (tunable): the output value.
        VALUE = 0 => "value",
        /// Output `y = value`.
        Y = 1 => "y",
    }
    /// `value = 0`.
    pub fn new() -> Self {
        Constant { value: 0.0 }
    }
    fn load(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.value = v[Self::VALUE];
        Ok(())
    }
    /// The output at time `t`: `value`.
    pub fn value(&self, _t: f64) -> f64 {
        self.value
    }
}

static CONSTANT: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Constant",
        "constant source y = value",
        vec![VarSpec::tunable("value", "", 0.0).describe("output value"), VarSpec::output("y", "").describe("output")],
    )
});
time_source!(Constant, CONSTANT);

/// `y = y0` before `t_step`, `y0 + amplitude` from `t_step` on (kernel
/// [`torsion_kernels::sources::Step`]).
#[derive(Debug, Clone)]
pub struct Step {
    k: kernel::Step,
}

impl Step {
    value_refs! {
        /// Parameter `t_step` (tunable): step instant (s); the new value holds at `t_step`.
        T_STEP = 0 => "t_step",
        /// Parameter `y0` (tunable): value before the step.
        Y0 = 1 => "y0",
        /// Parameter `amplitude` (tunable): height of the step.
        AMPLITUDE = 2 => "amplitude",
        /// Output `y`: `y0`, from `t_step` on `y0 + amplitude`.
        Y = 3 => "y",
    }
    /// `t_step = 0`, `y0 = 0`, `amplitude = 1`.
    pub fn new() -> Self {
        Step { k: kernel::Step { t_step: 0.0, y0: 0.0, amplitude: 1.0 } }
    }
    fn load(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.k = kernel::Step { t_step: v[Self::T_STEP], y0: v[Self::Y0], amplitude: v[Self::AMPLITUDE] };
        Ok(())
    }
    /// Whether `t` counts as at or after the step (with the round-off tolerance).
    pub fn after(&self, t: f64) -> bool {
        self.k.after(t)
    }
    /// The output at time `t` (s).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.k.value(t)
    }
}

static STEP: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Step",
        "step source y = y0 for t < t_step, y0 + amplitude for t >= t_step",
        vec![
            VarSpec::tunable("t_step", "s", 0.0).describe("step instant (the new value holds at t_step)"),
            VarSpec::tunable("y0", "", 0.0).describe("value before the step"),
            VarSpec::tunable("amplitude", "", 1.0).describe("height of the step"),
            VarSpec::output("y", "").describe("output"),
        ],
    )
});
time_source!(Step, STEP);

/// Ramp of `slope` from `t_start`, held after `t_end` (kernel [`torsion_kernels::sources::Ramp`]).
#[derive(Debug, Clone)]
pub struct Ramp {
    k: kernel::Ramp,
}

impl Ramp {
    value_refs! {
        /// Parameter `t_start` (tunable): start of the ramp (s).
        T_START = 0 => "t_start",
        /// Parameter `slope` (tunable): slope (output unit per second).
        SLOPE = 1 => "slope",
        /// Parameter `y0` (tunable): value before `t_start`.
        Y0 = 2 => "y0",
        /// Parameter `t_end` (tunable): end of the ramp (s, `≥ t_start`; default `f64::MAX`, no end).
        T_END = 3 => "t_end",
        /// Output `y = y0 + slope (min(max(t, t_start), t_end) − t_start)`.
        Y = 4 => "y",
    }
    /// `t_start = 0`, `slope = 1`, `y0 = 0`, no end.
    pub fn new() -> Self {
        Ramp { k: kernel::Ramp { t_start: 0.0, slope: 1.0, y0: 0.0, t_end: f64::MAX } }
    }
    fn load(&mut self, v: &[f64]) -> Result<(), BlockError> {
        let (t_start, t_end) = (v[Self::T_START], v[Self::T_END]);
        if t_end < t_start {
            return Err(BlockError::out_of_range("t_end", t_end, format!("t_end >= t_start (t_start = {t_start})")));
        }
        self.k = kernel::Ramp { t_start, slope: v[Self::SLOPE], y0: v[Self::Y0], t_end };
        Ok(())
    }
    /// The output at time `t` (s).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.k.value(t)
    }
}

static RAMP: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Ramp",
        "ramp source y = y0 + slope (t - t_start) on [t_start, t_end], held outside",
        vec![
            VarSpec::tunable("t_start", "s", 0.0).describe("start of the ramp"),
            VarSpec::tunable("slope", "", 1.0).describe("slope, output unit per second"),
            VarSpec::tunable("y0", "", 0.0).describe("value before t_start"),
            VarSpec::tunable("t_end", "s", f64::MAX).describe("end of the ramp, held after (default: no end)"),
            VarSpec::output("y", "").describe("output"),
        ],
    )
});
time_source!(Ramp, RAMP);

/// `y = offset + amplitude·sin(2π·freq·t + phase)` (kernel [`torsion_kernels::sources::Sine`]).
#[derive(Debug, Clone)]
pub struct Sine {
    k: kernel::Sine,
}

impl Sine {
    value_refs! {
        /// Parameter `amplitude` (tunable): amplitude.
        AMPLITUDE = 0 => "amplitude",
        /// Parameter `freq` (tunable): frequency (Hz, ≥ 0).
        FREQ = 1 => "freq",
        /// Parameter `phase` (tunable): phase at `t = 0` (rad).
        PHASE = 2 => "phase",
        /// Parameter `offset` (tunable): mean value.
        OFFSET = 3 => "offset",
        /// Output `y = offset + amplitude sin(2π freq t + phase)`.
        Y = 4 => "y",
    }
    /// `amplitude = 1`, `freq = 1` Hz, `phase = 0`, `offset = 0`.
    pub fn new() -> Self {
        Sine { k: kernel::Sine { amplitude: 1.0, freq: 1.0, phase: 0.0, offset: 0.0 } }
    }
    fn load(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.k = kernel::Sine {
            amplitude: v[Self::AMPLITUDE],
            freq: v[Self::FREQ],
            phase: v[Self::PHASE],
            offset: v[Self::OFFSET],
        };
        Ok(())
    }
    /// The output at time `t` (s).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.k.value::<StdMath>(t)
    }
}

static SINE: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Sine",
        "sine source y = offset + amplitude sin(2 pi freq t + phase)",
        vec![
            VarSpec::tunable("amplitude", "", 1.0).describe("amplitude"),
            VarSpec::tunable("freq", "Hz", 1.0).non_negative().describe("frequency"),
            VarSpec::tunable("phase", "rad", 0.0).describe("phase at t = 0"),
            VarSpec::tunable("offset", "", 0.0).describe("mean value"),
            VarSpec::output("y", "").describe("output"),
        ],
    )
});
time_source!(Sine, SINE);

#[cfg(test)]
mod tests {
    use super::*;
    use torsion_core::Instance;

    fn step_inst(t_step: f64) -> Instance {
        let mut i = Instance::new("step", Box::new(Step::new()));
        i.set("t_step", t_step).unwrap();
        i.set("y0", 2.0).unwrap();
        i.set("amplitude", 3.0).unwrap();
        i
    }

    #[test]
    fn step_value_before_at_and_after_t_step() {
        let mut b = Step::new();
        let mut v = STEP.start_values();
        v[Step::T_STEP] = 0.5;
        v[Step::Y0] = 2.0;
        v[Step::AMPLITUDE] = 3.0;
        b.configure(&v).unwrap();
        for (t, y) in [(0.0, 2.0), (0.4999, 2.0), (0.5 - 1e-9, 2.0), (0.5, 5.0), (0.5001, 5.0), (10.0, 5.0)] {
            b.evaluate(t, &mut v).unwrap();
            assert_eq!(v[Step::Y], y, "evaluate at t = {t}");
        }
        // do_step writes the value at t + h
        b.do_step(0.4, 0.1, &mut v).unwrap();
        assert_eq!(v[Step::Y], 5.0, "do_step(0.4, 0.1) lands at 0.5, which is after the step");
        b.do_step(0.3, 0.1, &mut v).unwrap();
        assert_eq!(v[Step::Y], 2.0);
        // through an instance: initialized at the step instant gives the new value
        let mut i = step_inst(0.0);
        i.initialize(0.0).unwrap();
        assert_eq!(i.get("y").unwrap(), 5.0);
    }

    #[test]
    fn step_t_step_not_a_multiple_of_the_step_appears_at_the_next_point() {
        let mut i = step_inst(0.0105);
        i.initialize(0.0).unwrap();
        for k in 1..=20 {
            i.step(1e-3).unwrap();
            let y = i.get("y").unwrap();
            assert_eq!(y, if k <= 10 { 2.0 } else { 5.0 }, "k = {k}, t = {}", i.time());
        }
    }

    #[test]
    fn step_is_robust_to_round_off_of_the_communication_point() {
        // ten sums of 0.1 are 0.9999999999999999, below t_step = 1
        let mut i = step_inst(1.0);
        i.initialize(0.0).unwrap();
        for _ in 0..9 {
            i.step(0.1).unwrap();
        }
        assert_eq!(i.get("y").unwrap(), 2.0);
        i.step(0.1).unwrap();
        assert!(i.time() < 1.0, "the test needs the round-off: t = {}", i.time());
        assert_eq!(i.get("y").unwrap(), 5.0, "t = {} counts as the step instant", i.time());
        // k h form: 3 x 0.3 = 0.8999999999999999 < 0.9
        let mut i = step_inst(0.9);
        i.initialize(0.0).unwrap();
        i.do_step(2.0 * 0.3, 0.3).unwrap();
        assert_eq!(i.get("y").unwrap(), 5.0);
        let mut b = Step::new();
        let mut v = STEP.start_values();
        v[Step::T_STEP] = 0.9;
        b.configure(&v).unwrap();
        assert!(b.after(3.0 * 0.3) && !b.after(0.9 - 1e-9), "tolerance is far below any step size");
        // the tolerance is relative for large t_step
        v[Step::T_STEP] = 1e6;
        b.configure(&v).unwrap();
        assert!(b.after(1e6 - 5e-7) && !b.after(1e6 - 1e-5));
    }

    #[test]
    fn ramp_starts_rises_and_holds() {
        let mut i = Instance::new("ramp", Box::new(Ramp::new()));
        i.set("t_start", 1.0).unwrap();
        i.set("slope", 2.0).unwrap();
        i.set("y0", -1.0).unwrap();
        i.set("t_end", 3.0).unwrap();
        i.initialize(0.0).unwrap();
        let mut seen = Vec::new();
        for _ in 0..16 {
            i.step(0.25).unwrap();
            seen.push((i.time(), i.get("y").unwrap()));
        }
        for (t, y) in seen {
            let expect = if t <= 1.0 {
                -1.0
            } else if t <= 3.0 {
                -1.0 + 2.0 * (t - 1.0)
            } else {
                3.0
            };
            assert!((y - expect).abs() < 1e-12, "t = {t}: {y} vs {expect}");
        }
        // default t_end: no end
        let mut r = Instance::new("ramp", Box::new(Ramp::new()));
        r.initialize(0.0).unwrap();
        r.do_step(1e4, 1.0).unwrap();
        assert_eq!(r.get("y").unwrap(), 10001.0);
    }

    #[test]
    fn ramp_t_end_before_t_start_is_an_error_naming_it() {
        let mut i = Instance::new("ramp", Box::new(Ramp::new()));
        i.set("t_start", 2.0).unwrap();
        i.set("t_end", 1.0).unwrap();
        let e = i.initialize(0.0).unwrap_err().to_string();
        assert!(e.contains("t_end = 1") && e.contains("t_end >= t_start (t_start = 2)"), "{e}");
        let e = i.set("t_start", f64::INFINITY).unwrap_err().to_string();
        assert!(e.contains("t_start = inf") && e.contains("finite real"), "{e}");
    }

    #[test]
    fn sine_values_at_quarter_periods_and_bad_frequency() {
        let mut i = Instance::new("sin", Box::new(Sine::new()));
        i.set("amplitude", 2.0).unwrap();
        i.set("freq", 5.0).unwrap();
        i.set("phase", std::f64::consts::FRAC_PI_2).unwrap();
        i.set("offset", 1.0).unwrap();
        i.initialize(0.0).unwrap();
        assert!((i.get("y").unwrap() - 3.0).abs() < 1e-12, "cos at t = 0");
        // period 0.2 s: quarter periods 0.05 s give 1 + 2 cos(k pi/2)
        for (k, y) in [(1, 1.0), (2, -1.0), (3, 1.0), (4, 3.0)] {
            i.step(0.05).unwrap();
            assert!((i.get("y").unwrap() - y).abs() < 1e-12, "k = {k}");
        }
        let e = i.set("freq", -1.0).unwrap_err().to_string();
        assert!(e.contains("freq = -1") && e.contains("[0, inf)"), "{e}");
    }

    #[test]
    fn constant_holds_its_value_and_retunes() {
        let mut i = Instance::new("c", Box::new(Constant::new()));
        i.set("value", 4.5).unwrap();
        i.initialize(0.0).unwrap();
        assert_eq!(i.get("y").unwrap(), 4.5);
        i.step(0.1).unwrap();
        assert_eq!(i.get("y").unwrap(), 4.5);
        i.set("value", -1.0).unwrap();
        assert_eq!(i.get("y").unwrap(), -1.0);
        let e = i.set("value", f64::NAN).unwrap_err().to_string();
        assert!(e.contains("value = NaN"), "{e}");
    }
}
