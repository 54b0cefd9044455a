//! Uniform quantizer (memoryless, direct feedthrough).
//!
//! ```text
//! y = offset + q · R((u − offset) / q)
//! ```
//!
//! The output levels are `offset + k·q`, `k` integer. `R` is chosen by the
//! integer parameter `mode`:
//!
//! | mode | `R`                                  | `R(2.5)` | `R(−2.5)` | `R(−1.2)` |
//! |------|--------------------------------------|----------|-----------|-----------|
//! | 0    | round half away from zero            | 3        | −3        | −1        |
//! | 1    | floor (toward −∞; a counter)         | 2        | −3        | −2        |
//! | 2    | truncate toward zero                 | 2        | −2        | −1        |
//! | 3    | round half to even (IEEE, unbiased)  | 2        | −2        | −1        |
//!
//! Round-off: the argument `(u − offset)/q` is first snapped to the nearest
//! multiple of ½ when it lies within `1e-9·max(1, |·|)` of it, so decimal inputs
//! on an edge or a half-way point behave as written (`u = 0.3`, `q = 0.1`,
//! floor gives `0.3`, not `0.2`). Quantization error: `|y − u| ≤ q/2` for modes
//! 0 and 3, `0 ≤ u − y < q` for mode 1, `|y| ≤ |u|` about the offset for mode 2.
//!
//! Variables (all tunable, the block has no state): `q` step (> 0), `mode`
//! (integer 0..=3), `offset` level offset; input `u`; output `y`, same unit as
//! `u` (units are left empty because the block is generic).

use std::sync::LazyLock;
use torsion_core::{Block, BlockError, BlockSpec, VarSpec};
use torsion_kernels::{quantizer as kernel, StdMath};

/// The rounding rule `R` of a [`Quantizer`] (mode 0 `HalfAway`, 1 `Floor`, 2 `Truncate`,
/// 3 `HalfEven`).
pub use torsion_kernels::quantizer::Rounding;

/// The rule of the integer `mode` parameter, or the error naming `mode` and the allowed values.
pub fn rounding(mode: f64) -> Result<Rounding, BlockError> {
    Rounding::from_mode(mode).ok_or_else(|| {
        BlockError::out_of_range("mode", mode, "0 (round half away), 1 (floor), 2 (truncate) or 3 (round half even)")
    })
}

/// Uniform quantizer (kernel [`torsion_kernels::quantizer`]).
#[derive(Debug, Clone)]
pub struct Quantizer {
    p: kernel::Params,
}

impl Default for Quantizer {
    fn default() -> Self {
        Self::new()
    }
}

impl Quantizer {
    value_refs! {
        /// Parameter `q` (tunable): quantization step (unit of `u`, > 0).
        Q = 0 => "q",
        /// Parameter `mode` (tunable, integer 0..=3): the rounding rule, [`Rounding`].
        MODE = 1 => "mode",
        /// Parameter `offset` (tunable): the levels are `offset + k q` (unit of `u`).
        OFFSET = 2 => "offset",
        /// Input `u`: the signal.
        U = 3 => "u",
        /// Output `y`: the quantized signal `offset + q R((u − offset)/q)`.
        Y = 4 => "y",
    }

    /// A quantizer with the start values: `q = 1`, `offset = 0`, round half away from zero.
    pub fn new() -> Self {
        Quantizer { p: kernel::Params { q: 1.0, offset: 0.0, rule: Rounding::HalfAway } }
    }

    /// `offset + q · R((u − offset)/q)`.
    pub fn quantize(&self, u: f64) -> f64 {
        kernel::quantize::<StdMath>(&self.p, u)
    }
}

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Quantizer",
        "uniform quantizer y = offset + q R((u - offset)/q)",
        vec![
            VarSpec::tunable("q", "", 1.0).positive().describe("quantization step"),
            VarSpec::tunable("mode", "1", 0.0)
                .integer()
                .range(0.0, 3.0)
                .describe("0 round half away from zero, 1 floor, 2 truncate, 3 round half even"),
            VarSpec::tunable("offset", "", 0.0).describe("levels are offset + k q"),
            VarSpec::input("u", "", 0.0).describe("input"),
            VarSpec::output("y", "").feedthrough(&[Quantizer::U]).describe("quantized input"),
        ],
    )
});

impl Block for Quantizer {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.p = kernel::Params { q: v[Self::Q], offset: v[Self::OFFSET], rule: rounding(v[Self::MODE])? };
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.evaluate(t0, v)?;
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[Self::Y] = self.quantize(v[Self::U]);
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64, _v: &mut [f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn state(&mut self, _out: &mut Vec<f64>) -> Result<(), BlockError> {
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        torsion_core::restore_into(&mut [], s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use torsion_core::Instance;

    fn quantize(q: f64, mode: f64, offset: f64, u: f64) -> f64 {
        let mut i = Instance::new("qz", Box::new(Quantizer::new()));
        i.set("q", q).unwrap();
        i.set("mode", mode).unwrap();
        i.set("offset", offset).unwrap();
        i.set("u", u).unwrap();
        i.initialize(0.0).unwrap();
        i.get("y").unwrap()
    }

    #[test]
    fn quantizer_modes_on_negative_and_half_way_values() {
        // q = 0.5 makes every case exact in binary; u/q = 2.5, -2.5, 1.5, -1.2, 0.2, -0.2
        let cases: [(f64, [f64; 4]); 6] = [
            (1.25, [1.5, 1.0, 1.0, 1.0]),
            (-1.25, [-1.5, -1.5, -1.0, -1.0]),
            (0.75, [1.0, 0.5, 0.5, 1.0]),
            (-0.6, [-0.5, -1.0, -0.5, -0.5]),
            (0.1, [0.0, 0.0, 0.0, 0.0]),
            (-0.1, [0.0, -0.5, 0.0, 0.0]),
        ];
        for (u, ys) in cases {
            for (mode, y) in ys.iter().enumerate() {
                assert_eq!(quantize(0.5, mode as f64, 0.0, u), *y, "u = {u}, mode {mode}");
            }
        }
    }

    #[test]
    fn quantizer_offset_shifts_the_levels() {
        assert_eq!(quantize(1.0, 0.0, 0.25, 1.0), 1.25);
        assert_eq!(quantize(1.0, 1.0, 0.25, 1.0), 0.25);
        assert_eq!(quantize(1.0, 1.0, 0.25, 0.25), 0.25, "a level maps to itself");
        assert_eq!(quantize(1.0, 2.0, 0.25, -1.0), -0.75, "truncation toward the offset");
        assert_eq!(quantize(1.0, 2.0, 0.25, -0.5), 0.25);
    }

    #[test]
    fn quantizer_decimal_steps_are_not_put_one_level_low_by_round_off() {
        assert!((quantize(0.1, 1.0, 0.0, 0.3) - 0.3).abs() < 1e-15);
        assert!((quantize(0.1, 2.0, 0.0, -0.7) + 0.7).abs() < 1e-15);
        // 0.25 / 0.1 is a half-way point: away -> 0.3, even -> 0.2
        assert!((quantize(0.1, 0.0, 0.0, 0.25) - 0.3).abs() < 1e-15);
        assert!((quantize(0.1, 3.0, 0.0, 0.25) - 0.2).abs() < 1e-15);
    }

    #[test]
    fn quantizer_error_bounds_and_idempotence_hold_on_a_sweep() {
        let q = 0.37;
        for mode in 0..4 {
            let mut b = Quantizer::new();
            let mut v = SPEC.start_values();
            v[Quantizer::Q] = q;
            v[Quantizer::MODE] = mode as f64;
            b.configure(&v).unwrap();
            for k in -500..=500 {
                let u = k as f64 * 0.0173;
                let y = b.quantize(u);
                let n = y / q;
                assert!((n - n.round()).abs() < 1e-9, "{y} is on the grid");
                assert!((b.quantize(y) - y).abs() < 1e-12, "Q(Q(u)) = Q(u)");
                match mode {
                    0 | 3 => assert!((y - u).abs() <= q / 2.0 + 1e-12),
                    1 => assert!(u - y >= -1e-12 && u - y < q),
                    _ => assert!(y.abs() <= u.abs() + 1e-12 && (u - y).abs() < q),
                }
            }
        }
    }

    #[test]
    fn quantizer_bad_parameters_name_variable_and_range_and_retune_applies() {
        let mut i = Instance::new("qz", Box::new(Quantizer::new()));
        let e = i.set("q", 0.0).unwrap_err().to_string();
        assert!(e.contains("q = 0") && e.contains("(0, inf)"), "{e}");
        let e = i.set("mode", 4.0).unwrap_err().to_string();
        assert!(e.contains("mode = 4") && e.contains("[0, 3]"), "{e}");
        let e = i.set("mode", 1.5).unwrap_err().to_string();
        assert!(e.contains("mode = 1.5") && e.contains("integer"), "{e}");
        assert!(rounding(7.0).unwrap_err().to_string().contains("mode = 7"));
        i.set("u", 2.7).unwrap();
        i.initialize(0.0).unwrap();
        assert_eq!(i.get("y").unwrap(), 3.0);
        i.set("mode", 1.0).unwrap();
        assert_eq!(i.get("y").unwrap(), 2.0, "tunable mode applies between steps");
        i.step(0.1).unwrap();
        assert_eq!(i.get("y").unwrap(), 2.0);
    }
}
