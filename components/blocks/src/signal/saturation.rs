//! Saturation (limiter), memoryless with direct feedthrough.
//!
//! ```text
//! y        = min(max(u, lo), hi)
//! at_limit = −1 if u < lo,  +1 if u > hi,  0 otherwise
//! ```
//!
//! `at_limit` is non-zero only when the input is strictly beyond a limit, i.e.
//! when the output is actually clipped (an input exactly at a limit passes
//! unchanged and reads 0); it is meant for anti-windup logic and for counting
//! saturated samples. The defaults `lo = −3.84`, `hi = 3.84` are the maximum
//! torque of the 000 bench's drive servomotor in N·m (000 Sec. IV); the unit
//! strings are empty because the block is generic (use it on any signal).
//!
//! Limits are tunable. `configure` requires `lo ≤ hi` (`lo = hi` gives a
//! constant output); a retune that would violate it is rejected and rolled back
//! by the instance, so when moving both limits past each other set them in one
//! call (`set_real(&[LO, HI], ..)`) or in the order that keeps `lo ≤ hi`.
//!
//! Variables: `lo`, `hi` limits; input `u`; outputs `y` (same unit as `u`) and
//! `at_limit` (integer −1/0/+1).

use std::sync::LazyLock;
use torsion_core::{restore_into, Block, BlockError, BlockSpec, VarSpec};
use torsion_kernels::saturation as kernel;

/// Limiter with a limit flag (kernel [`torsion_kernels::saturation`]).
#[derive(Debug, Clone)]
pub struct Saturation {
    p: kernel::Params,
}

impl Default for Saturation {
    fn default() -> Self {
        Self::new()
    }
}

impl Saturation {
    value_refs! {
        /// Parameter `lo` (tunable): lower limit, `≤ hi` (unit of `u`; default −3.84).
        LO = 0 => "lo",
        /// Parameter `hi` (tunable): upper limit, `≥ lo` (unit of `u`; default 3.84).
        HI = 1 => "hi",
        /// Input `u`: the signal.
        U = 2 => "u",
        /// Output `y`: `min(max(u, lo), hi)`.
        Y = 3 => "y",
        /// Output `at_limit` (integer): `−1` when `u < lo`, `+1` when `u > hi`, else 0.
        AT_LIMIT = 4 => "at_limit",
    }

    /// Default limit: the 000 bench's servomotor torque limit, N·m (000 Sec. IV).
    pub const BENCH_LIMIT: f64 = 3.84;

    /// A limiter with the bench limits `lo = −3.84`, `hi = 3.84` ([`Saturation::BENCH_LIMIT`]).
    pub fn new() -> Self {
        Saturation { p: kernel::Params { lo: -Self::BENCH_LIMIT, hi: Self::BENCH_LIMIT } }
    }

    /// `(y, at_limit)` for input `u`.
    pub fn apply(&self, u: f64) -> (f64, f64) {
        kernel::apply(&self.p, u)
    }
}

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Saturation",
        "limiter y = min(max(u, lo), hi) with limit flag",
        vec![
            VarSpec::tunable("lo", "", -Saturation::BENCH_LIMIT)
                .describe("lower limit (default: 000 bench torque limit -3.84 N.m)"),
            VarSpec::tunable("hi", "", Saturation::BENCH_LIMIT)
                .describe("upper limit (default: 000 bench torque limit 3.84 N.m)"),
            VarSpec::input("u", "", 0.0).describe("input"),
            VarSpec::output("y", "").feedthrough(&[Saturation::U]).describe("limited input"),
            VarSpec::output("at_limit", "1")
                .integer()
                .feedthrough(&[Saturation::U])
                .describe("-1 below lo, +1 above hi, 0 inside"),
        ],
    )
});

impl Block for Saturation {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        let (lo, hi) = (v[Self::LO], v[Self::HI]);
        if lo > hi {
            return Err(BlockError::out_of_range("lo", lo, format!("lo <= hi (hi = {hi})")));
        }
        self.p = kernel::Params { lo, hi };
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.evaluate(t0, v)?;
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let (y, flag) = self.apply(v[Self::U]);
        v[Self::Y] = y;
        v[Self::AT_LIMIT] = flag;
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64, _v: &mut [f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn state(&mut self, _out: &mut Vec<f64>) -> Result<(), BlockError> {
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        restore_into(&mut [], s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use torsion_core::Instance;

    fn inst() -> Instance {
        Instance::new("sat", Box::new(Saturation::new()))
    }

    #[test]
    fn saturation_clips_at_the_bench_limits_and_flags_the_side() {
        let mut i = inst();
        i.initialize(0.0).unwrap();
        // 000 Sec. IV: +-3.84 N.m
        assert_eq!(i.get("lo").unwrap(), -3.84);
        assert_eq!(i.get("hi").unwrap(), 3.84);
        for (u, y, f) in [
            (0.0, 0.0, 0.0),
            (2.0, 2.0, 0.0),
            (-3.84, -3.84, 0.0),
            (3.84, 3.84, 0.0),
            (3.8400001, 3.84, 1.0),
            (100.0, 3.84, 1.0),
            (-5.0, -3.84, -1.0),
        ] {
            i.set("u", u).unwrap();
            assert_eq!(i.get("y").unwrap(), y, "u = {u}");
            assert_eq!(i.get("at_limit").unwrap(), f, "u = {u}");
        }
        let mut f = [0i32];
        i.get_integer(&[Saturation::AT_LIMIT as u32], &mut f).unwrap();
        assert_eq!(f[0], -1);
    }

    #[test]
    fn saturation_lo_above_hi_is_an_error_and_retune_is_rolled_back() {
        let mut i = inst();
        i.set("lo", 5.0).unwrap();
        let e = i.initialize(0.0).unwrap_err().to_string();
        assert!(e.contains("lo = 5") && e.contains("lo <= hi (hi = 3.84)"), "{e}");

        let mut i = inst();
        i.set("u", 10.0).unwrap();
        i.initialize(0.0).unwrap();
        i.set("hi", 1.0).unwrap();
        assert_eq!(i.get("y").unwrap(), 1.0, "tunable limit applies between steps");
        i.step(1e-3).unwrap();
        let e = i.set("hi", -4.0).unwrap_err().to_string();
        assert!(e.contains("lo = -3.84") && e.contains("hi = -4"), "{e}");
        assert_eq!(i.get("hi").unwrap(), 1.0, "rejected retune leaves the old value");
        // both limits at once, crossing the old ones
        i.set_real(&[Saturation::LO as u32, Saturation::HI as u32], &[20.0, 30.0]).unwrap();
        assert_eq!(i.get("y").unwrap(), 20.0);
        assert_eq!(i.get("at_limit").unwrap(), -1.0);
        // lo = hi is allowed: a constant output
        i.set_real(&[Saturation::LO as u32, Saturation::HI as u32], &[2.0, 2.0]).unwrap();
        assert_eq!(i.get("y").unwrap(), 2.0);
        assert!(i.set("lo", f64::NAN).is_err(), "non-finite limit rejected");
    }
}
