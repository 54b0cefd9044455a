//! The static description of a block kind: its variable table and capabilities.

use crate::var::{Causality, ValueRef, VarSpec};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// Static description of a block (the content of an FMI `modelDescription.xml`).
///
/// Invariants, checked by [`BlockSpec::validate`]: variable names are unique;
/// `depends_on` is empty for non-outputs and lists only inputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlockSpec {
    /// Block kind, e.g. `TwoMass`. Also the FMI model identifier.
    pub kind: Cow<'static, str>,
    /// One-line description.
    pub description: Cow<'static, str>,
    /// Variable table; the value reference of `vars[i]` is `i`.
    pub vars: Vec<VarSpec>,
    /// The block may be stepped with any `h > 0` (false for sampled blocks,
    /// which need `h` equal to their sample time).
    pub variable_step: bool,
}

impl BlockSpec {
    /// A variable-step block kind with its variable table (checked by [`BlockSpec::validate`]
    /// in debug builds).
    pub fn new(kind: &'static str, description: &'static str, vars: Vec<VarSpec>) -> Self {
        let spec =
            BlockSpec { kind: Cow::Borrowed(kind), description: Cow::Borrowed(description), vars, variable_step: true };
        debug_assert_eq!(spec.validate(), Ok(()));
        spec
    }
    /// Mark the block as sampled (fixed step only).
    pub fn sampled(mut self) -> Self {
        self.variable_step = false;
        self
    }

    /// Check the table's invariants; `Err` names the offending variable.
    pub fn validate(&self) -> Result<(), String> {
        let mut names = std::collections::HashSet::with_capacity(self.vars.len());
        for v in &self.vars {
            if !names.insert(v.name.as_ref()) {
                return Err(format!("{}: duplicate variable name '{}'", self.kind, v.name));
            }
            if v.causality != Causality::Output && !v.depends_on.is_empty() {
                return Err(format!("{}: '{}' is not an output but lists dependencies", self.kind, v.name));
            }
            for &d in &v.depends_on {
                match self.vars.get(d as usize) {
                    Some(w) if w.causality == Causality::Input => {}
                    _ => {
                        return Err(format!(
                            "{}: output '{}' depends on vr {d}, which is not an input",
                            self.kind, v.name
                        ))
                    }
                }
            }
        }
        Ok(())
    }

    /// For `name` = `a[i]` or `a[i,j,…]` that is not in the table while elements of the array `a`
    /// are (an FMU's FMI 3 array, elements named 1-based as in Modelica and SSP): the array and
    /// its elements' range, e.g. `("a", "3 elements, a[1] … a[3]")`; `None` otherwise.
    /// Linear in the table (for error messages only).
    pub fn array_range(&self, name: &str) -> Option<(String, String)> {
        fn index(n: &str) -> Option<(&str, Vec<u64>)> {
            let (base, rest) = n.split_once('[')?;
            let idx = rest.strip_suffix(']')?;
            let idx: Option<Vec<u64>> = idx.split(',').map(|k| k.trim().parse().ok()).collect();
            Some((base, idx?))
        }
        let base = name.split_once('[')?.0;
        let (mut count, mut last) = (0usize, Vec::new());
        for (b, ix) in self.vars.iter().filter_map(|v| index(&v.name)) {
            if b == base && !ix.is_empty() && (last.is_empty() || ix.len() == last.len()) {
                if last.is_empty() {
                    last = ix;
                } else {
                    last.iter_mut().zip(&ix).for_each(|(m, k)| *m = (*m).max(*k));
                }
                count += 1;
            }
        }
        if count == 0 {
            return None;
        }
        let join = |ix: &[u64]| ix.iter().map(u64::to_string).collect::<Vec<_>>().join(",");
        let first = join(&vec![1; last.len()]);
        let shape = if last.len() == 1 {
            format!("{count} elements")
        } else {
            format!("{} elements ({})", count, last.iter().map(u64::to_string).collect::<Vec<_>>().join("×"))
        };
        Some((base.to_string(), format!("{shape}, {base}[{first}] … {base}[{}]", join(&last))))
    }

    /// Value reference of the variable called `name`.
    pub fn vr(&self, name: &str) -> Option<ValueRef> {
        self.vars.iter().position(|v| v.name == name).map(|i| i as ValueRef)
    }
    /// The variable with value reference `vr`.
    pub fn var(&self, vr: ValueRef) -> Option<&VarSpec> {
        self.vars.get(vr as usize)
    }
    /// Value references of all variables of the given causality, in table order.
    pub fn with_causality(&self, c: Causality) -> impl Iterator<Item = ValueRef> + '_ {
        self.vars.iter().enumerate().filter(move |(_, v)| v.causality == c).map(|(i, _)| i as ValueRef)
    }
    /// Whether any output depends directly on an input.
    pub fn has_feedthrough(&self) -> bool {
        self.vars.iter().any(|v| !v.depends_on.is_empty())
    }
    /// Comma-separated variable names (for error messages).
    pub fn names(&self) -> String {
        self.vars.iter().map(|v| v.name.as_ref()).collect::<Vec<_>>().join(", ")
    }
    /// Start values of all variables, indexed by value reference.
    pub fn start_values(&self) -> Vec<f64> {
        self.vars.iter().map(|v| v.start).collect()
    }
}
