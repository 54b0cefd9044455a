//! Gain (`Gain`): `y = k·u`, memoryless with direct feedthrough.
//!
//! ```text
//! y = k · u
//! ```
//!
//! `k` is tunable (a retune applies from the next evaluation on); units are empty (generic: `k`
//! carries the unit of `y` per unit of `u`). No state: `evaluate` and `initialize` write `y`,
//! `do_step` does nothing. The arithmetic is [`gain`].
//!
//! Variables: parameter `k` (default 1); input `u`; output `y`.

use std::sync::LazyLock;
use torsion_core::{restore_into, Block, BlockError, BlockSpec, VarSpec};

/// `k·u`.
#[inline]
pub fn gain(k: f64, u: f64) -> f64 {
    k * u
}

/// Static gain.
#[derive(Debug, Clone)]
pub struct Gain {
    k: f64,
}

impl Default for Gain {
    fn default() -> Self {
        Self::new()
    }
}

impl Gain {
    value_refs! {
        /// Parameter `k` (tunable): the gain.
        K = 0 => "k",
        /// Input `u`.
        U = 1 => "u",
        /// Output `y = k u`.
        Y = 2 => "y",
    }
    /// `k = 1`.
    pub fn new() -> Self {
        Gain { k: 1.0 }
    }
}

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Gain",
        "gain y = k u",
        vec![
            VarSpec::tunable("k", "", 1.0).describe("gain"),
            VarSpec::input("u", "", 0.0).describe("input"),
            VarSpec::output("y", "").feedthrough(&[Gain::U]).describe("k u"),
        ],
    )
});

impl Block for Gain {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.k = v[Self::K];
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.evaluate(t0, v)?;
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[Self::Y] = gain(self.k, v[Self::U]);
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

    #[test]
    fn gain_multiplies_exactly_and_retunes() {
        let mut i = Instance::new("g", Box::new(Gain::new()));
        i.set("k", 2.5).unwrap();
        i.set("u", 4.0).unwrap();
        i.initialize(0.0).unwrap();
        assert_eq!(i.get("y").unwrap(), 10.0);
        for (u, y) in [(-0.5, -1.25), (0.0, 0.0), (1e-300, 2.5e-300)] {
            i.set("u", u).unwrap();
            assert_eq!(i.get("y").unwrap(), y, "u = {u}");
        }
        i.step(0.1).unwrap();
        i.set("k", -3.0).unwrap();
        assert_eq!(i.get("y").unwrap(), -3e-300);
        let mut d = Instance::new("g", Box::new(Gain::new()));
        d.set("u", 7.0).unwrap();
        d.initialize(0.0).unwrap();
        assert_eq!(d.get("y").unwrap(), 7.0, "default k = 1");
        assert_eq!(SPEC.vars[Gain::Y].depends_on, vec![Gain::U as u32]);
    }

    #[test]
    fn gain_bad_values_name_the_block_variable_and_value() {
        let mut i = Instance::new("g", Box::new(Gain::new()));
        let e = i.set("k", f64::NAN).unwrap_err().to_string();
        assert!(e.contains("'g' (Gain)") && e.contains("k = NaN") && e.contains("finite real"), "{e}");
        let e = i.set("u", f64::INFINITY).unwrap_err().to_string();
        assert!(e.contains("'g' (Gain)") && e.contains("u = inf"), "{e}");
    }
}
