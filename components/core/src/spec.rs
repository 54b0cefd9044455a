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
