//! Sum of `n` signed inputs (`Sum`), memoryless with direct feedthrough.
//!
//! ```text
//! y = s_1 u1 + s_2 u2 + … + s_n un          s_i = +1 or −1, summed in index order
//! ```
//!
//! The signs are the structural argument `signs` (`Arg::Text`), one character per input:
//! `+` or `−` written as `-`, e.g. `"+-"` for the error `u1 − u2` of a loop or `"++"` to add an
//! excitation to a torque. Default `"++"`; `1 ≤ n ≤` [`MAX_INPUTS`]. Because the number of inputs
//! shapes the variable table, the signs are not a parameter (FMU export:
//! `Settings::new().arg("signs", Arg::Text("+-+".into()))`, CLI `torsion export-fmu Sum --arg
//! signs=+-+`, a system description `"args": {"signs": "+-+"}`).
//!
//! No parameters, no state: `evaluate` writes `y` from the inputs, `initialize` too, `do_step`
//! does nothing. Every output depends on every input (`depends_on = [u1 … un]`). Units are
//! empty (generic: connect signals of one unit). The arithmetic is [`signed_sum`].
//!
//! Variables: inputs `u1 … un` (start 0); output `y`.

use crate::registry::{Arg, Args};
use torsion_core::{restore_into, Block, BlockError, BlockSpec, VarSpec};

/// The largest number of inputs (the length of `signs`).
pub const MAX_INPUTS: usize = 64;

/// `Σ s_i u_i` in index order; `negative[i]` is `s_i = −1`.
#[inline]
pub fn signed_sum(negative: &[bool], u: &[f64]) -> f64 {
    negative.iter().zip(u).fold(0.0, |acc, (&neg, &x)| if neg { acc - x } else { acc + x })
}

/// Sum of signed inputs.
#[derive(Debug, Clone)]
pub struct Sum {
    spec: BlockSpec,
    /// `s_i = −1`, by input.
    negative: Vec<bool>,
}

impl Default for Sum {
    fn default() -> Self {
        Self::new("++").expect("the default signs are valid")
    }
}

impl Sum {
    /// Input `u_i` (1-based `i`) has value reference `i − 1`.
    pub fn input(i: usize) -> usize {
        i - 1
    }
    /// The output `y` comes after the `n` inputs.
    pub fn output(&self) -> usize {
        self.negative.len()
    }

    /// A sum with the signs `signs` (`+` / `-`, one per input).
    pub fn new(signs: &str) -> Result<Self, BlockError> {
        let n = signs.chars().count();
        if n == 0 || n > MAX_INPUTS {
            return Err(BlockError::Other(format!(
                "structural argument signs = \"{signs}\" has {n} signs; allowed 1 to {MAX_INPUTS}, one '+' or '-' per input"
            )));
        }
        let mut negative = Vec::with_capacity(n);
        for (i, c) in signs.chars().enumerate() {
            match c {
                '+' => negative.push(false),
                '-' => negative.push(true),
                _ => {
                    return Err(BlockError::Other(format!(
                    "structural argument signs = \"{signs}\": character {} is '{c}'; allowed '+' or '-', one per input",
                    i + 1
                )))
                }
            }
        }
        let mut vars: Vec<VarSpec> = (1..=n)
            .map(|i| {
                let sign = if negative[i - 1] { "subtracted" } else { "added" };
                VarSpec::input(format!("u{i}"), "", 0.0).describe_owned(format!("input {i} ({sign})"))
            })
            .collect();
        let all: Vec<usize> = (0..n).collect();
        let terms: Vec<String> = (1..=n)
            .map(|i| {
                format!(
                    "{}u{i}",
                    if negative[i - 1] {
                        "- "
                    } else if i > 1 {
                        "+ "
                    } else {
                        ""
                    }
                )
            })
            .collect();
        vars.push(VarSpec::output("y", "").feedthrough(&all).describe_owned(format!("y = {}", terms.join(" "))));
        let spec =
            BlockSpec::new("Sum", "sum of signed inputs y = s1 u1 + ... + sn un (signs from the argument signs)", vars);
        Ok(Sum { spec, negative })
    }

    /// From structural arguments: `signs` (`Arg::Text`, default `"++"`).
    pub fn from_args(args: &Args) -> Result<Box<dyn Block>, BlockError> {
        match args.get("signs") {
            None => Ok(Box::new(Self::default())),
            Some(Arg::Text(s)) => Ok(Box::new(Self::new(s)?)),
            Some(other) => Err(BlockError::Other(format!(
                "structural argument 'signs' must be a text of '+' and '-', one per input (e.g. \"+-\"), got {other:?}"
            ))),
        }
    }

    /// The signs, `+1` or `−1` per input.
    pub fn signs(&self) -> Vec<f64> {
        self.negative.iter().map(|&n| if n { -1.0 } else { 1.0 }).collect()
    }
}

impl Block for Sum {
    fn spec(&self) -> &BlockSpec {
        &self.spec
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.evaluate(t0, v)?;
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        let n = self.negative.len();
        v[n] = signed_sum(&self.negative, &v[..n]);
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
    use crate::registry::create;
    use torsion_core::Instance;

    fn sum(signs: &str) -> Instance {
        let mut a = Args::new();
        a.insert("signs".into(), Arg::Text(signs.into()));
        let mut i = Instance::new("sum", create("Sum", &a).unwrap());
        i.initialize(0.0).unwrap();
        i
    }

    #[test]
    fn sum_adds_and_subtracts_exactly_in_index_order() {
        let mut i = sum("+-+");
        assert_eq!(i.get("y").unwrap(), 0.0);
        // the last case shows the index order: (−3 − 1e300) + 1e300 = 0 in f64 (−3 is lost)
        for (u, y) in [([1.0, 2.0, 4.0], 3.0), ([0.5, -0.25, 0.125], 0.875), ([-3.0, 1e300, 1e300], 0.0)] {
            for (k, x) in u.iter().enumerate() {
                i.set(&format!("u{}", k + 1), *x).unwrap();
            }
            assert_eq!(i.get("y").unwrap(), y, "u = {u:?}");
        }
        // index order: (1e16 + 1) − 1e16 = 0 in f64 (1 is lost), while (1e16 − 1e16) + 1 would be 1
        let mut j = sum("++-");
        j.set("u1", 1e16).unwrap();
        j.set("u2", 1.0).unwrap();
        j.set("u3", 1e16).unwrap();
        assert_eq!(j.get("y").unwrap(), 0.0);
        let mut j = sum("+-+");
        j.set("u1", 1e16).unwrap();
        j.set("u2", 1e16).unwrap();
        j.set("u3", 1.0).unwrap();
        assert_eq!(j.get("y").unwrap(), 1.0);
        // one input: a sign inverter; the default is "++"
        let mut neg = sum("-");
        neg.set("u1", 2.5).unwrap();
        assert_eq!(neg.get("y").unwrap(), -2.5);
        let mut d = Instance::new("sum", create("Sum", &Args::new()).unwrap());
        d.initialize(0.0).unwrap();
        d.set("u1", 2.0).unwrap();
        d.set("u2", 3.0).unwrap();
        assert_eq!(d.get("y").unwrap(), 5.0);
        // every input is a feedthrough input of y, and the table has n inputs and y
        let s = create("Sum", &{
            let mut a = Args::new();
            a.insert("signs".into(), Arg::Text("+-+-".into()));
            a
        })
        .unwrap();
        let spec = s.spec();
        assert_eq!(spec.validate(), Ok(()));
        assert_eq!(spec.names(), "u1, u2, u3, u4, y");
        assert_eq!(spec.vars[4].depends_on, vec![0, 1, 2, 3]);
        assert_eq!(spec.vars[4].description, "y = u1 - u2 + u3 - u4");
    }

    #[test]
    fn sum_bad_signs_are_one_error_naming_the_argument_and_the_character() {
        let bad = |a: Arg| {
            let mut args = Args::new();
            args.insert("signs".into(), a);
            create("Sum", &args).err().expect("rejected").to_string()
        };
        let e = bad(Arg::Text("+*-".into()));
        assert!(e.contains("'Sum'") && e.contains("signs = \"+*-\"") && e.contains("character 2 is '*'"), "{e}");
        let e = bad(Arg::Text(String::new()));
        assert!(e.contains("has 0 signs") && e.contains("1 to 64"), "{e}");
        let e = bad(Arg::Text("+".repeat(65)));
        assert!(e.contains("has 65 signs") && e.contains("1 to 64"), "{e}");
        let e = bad(Arg::Num(3.0));
        assert!(e.contains("'signs' must be a text"), "{e}");
        assert!(Sum::new(&"-".repeat(64)).is_ok());
        let mut a = Args::new();
        a.insert("n".into(), Arg::Num(2.0));
        let e = create("Sum", &a).err().expect("rejected").to_string();
        assert!(e.contains("unknown structural argument 'n'") && e.contains("accepted: signs"), "{e}");
    }
}
