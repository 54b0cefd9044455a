//! Variable descriptions: the static table every block publishes.
//!
//! The vocabulary follows FMI 2.0 (`ScalarVariable`): causality, variability,
//! type, unit, start, min/max. One value-reference space is shared by all
//! types of a block, and **the value reference of a variable is its index in
//! the block's table** (and in its value vector). Integers and booleans are
//! stored as `f64` in the value vector (booleans as 0.0 / 1.0, integers as
//! exactly representable whole numbers).

use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// Value reference: index of a variable in its block's table.
pub type ValueRef = u32;

/// Who sets or reads a variable (FMI 2.0 `causality`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Causality {
    /// Set before initialization (and, if tunable, between steps).
    Parameter,
    /// Driven by a connection or left at its start value.
    Input,
    /// Computed by the block.
    Output,
    /// Internal, visible for inspection and recording only.
    Local,
}

/// When a variable may change (FMI 2.0 `variability`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Variability {
    /// Fixed after initialization.
    Fixed,
    /// May be changed between steps (a bump-less retune for controllers).
    Tunable,
    /// Changes only at sample instants.
    Discrete,
    /// May change continuously in time.
    Continuous,
}

/// Type of a variable's value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum VarType {
    /// Real number.
    Real,
    /// Integer, stored as a whole `f64`.
    Integer,
    /// Boolean, stored as 0.0 or 1.0.
    Boolean,
}

/// Whether the start value of an output or local may be set before initialization
/// (FMI 2.0.4 §2.2.7 and FMI 3.0 §2.4.7 `initial`; the state tables: FMI 2.0.4 §4.2.4,
/// FMI 3.0 §2.3.2). Parameters and inputs follow their causality instead.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum Initial {
    /// Computed by the block (`initial="calculated"`, and every output and local of
    /// torsion's own blocks): never set.
    #[default]
    Calculated,
    /// `initial="approx"`: a guess for an iteration; settable before initialization
    /// ([`crate::Phase::Instantiated`]) only.
    Approx,
    /// `initial="exact"`: the start value is the initial value; settable before and
    /// during initialization.
    Exact,
}

impl Initial {
    /// The default, [`Initial::Calculated`] (for `skip_serializing_if`).
    pub fn is_calculated(&self) -> bool {
        *self == Initial::Calculated
    }
}

/// One row of a block's variable table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VarSpec {
    /// Variable name, unique in the table.
    pub name: Cow<'static, str>,
    /// Who sets or reads it.
    pub causality: Causality,
    /// When it may change.
    pub variability: Variability,
    /// Value type.
    pub ty: VarType,
    /// Unit symbol in SI (e.g. `rad/s`, `N.m`, `kg.m2`); empty when dimensionless.
    pub unit: Cow<'static, str>,
    /// Start value (the value after instantiation and reset).
    pub start: f64,
    /// Lower bound (inclusive unless `min_open`).
    pub min: f64,
    /// Upper bound (inclusive unless `max_open`).
    pub max: f64,
    /// The lower bound itself is not allowed (e.g. an inertia must be `> 0`).
    pub min_open: bool,
    /// The upper bound itself is not allowed.
    pub max_open: bool,
    /// One-line description.
    pub description: Cow<'static, str>,
    /// For outputs: the inputs (value references) this output depends on
    /// *directly* at the same time instant (direct feedthrough). Empty for
    /// outputs that depend on the state only.
    pub depends_on: Vec<ValueRef>,
    /// For inputs: whether the start value is a meaningful default. An input
    /// without one (`has_start == false`) must be connected in a system.
    pub has_start: bool,
    /// For outputs and locals: whether their start value may be set before
    /// initialization ([`Initial`]; an imported FMU's `initial="exact"` or `"approx"`).
    #[serde(default, skip_serializing_if = "Initial::is_calculated")]
    pub initial: Initial,
}

impl VarSpec {
    fn new(name: impl Into<Cow<'static, str>>, causality: Causality, variability: Variability) -> Self {
        VarSpec {
            name: name.into(),
            causality,
            variability,
            ty: VarType::Real,
            unit: Cow::Borrowed(""),
            start: 0.0,
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
            min_open: false,
            max_open: false,
            description: Cow::Borrowed(""),
            depends_on: Vec::new(),
            has_start: true,
            initial: Initial::Calculated,
        }
    }
    /// A fixed real parameter.
    pub fn param(name: impl Into<Cow<'static, str>>, unit: &'static str, start: f64) -> Self {
        Self::new(name, Causality::Parameter, Variability::Fixed).unit(unit).start(start)
    }
    /// A tunable real parameter (may change between steps).
    pub fn tunable(name: impl Into<Cow<'static, str>>, unit: &'static str, start: f64) -> Self {
        Self::new(name, Causality::Parameter, Variability::Tunable).unit(unit).start(start)
    }
    /// A continuous real input.
    pub fn input(name: impl Into<Cow<'static, str>>, unit: &'static str, start: f64) -> Self {
        Self::new(name, Causality::Input, Variability::Continuous).unit(unit).start(start)
    }
    /// A continuous real output (state-only until [`VarSpec::feedthrough`] is called).
    pub fn output(name: impl Into<Cow<'static, str>>, unit: &'static str) -> Self {
        Self::new(name, Causality::Output, Variability::Continuous).unit(unit)
    }
    /// A local (internal, observable) real variable.
    pub fn local(name: impl Into<Cow<'static, str>>, unit: &'static str) -> Self {
        Self::new(name, Causality::Local, Variability::Continuous).unit(unit)
    }
    /// Set the unit symbol.
    pub fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Cow::Borrowed(unit);
        self
    }
    /// Set the start value.
    pub fn start(mut self, start: f64) -> Self {
        self.start = start;
        self
    }
    /// Set the description.
    pub fn describe(mut self, text: &'static str) -> Self {
        self.description = Cow::Borrowed(text);
        self
    }
    /// Set the description from an owned string.
    pub fn describe_owned(mut self, text: String) -> Self {
        self.description = Cow::Owned(text);
        self
    }
    /// Inclusive range `[min, max]`.
    pub fn range(mut self, min: f64, max: f64) -> Self {
        self.min = min;
        self.max = max;
        self
    }
    /// Strictly positive: `(0, +inf)`.
    pub fn positive(mut self) -> Self {
        self.min = 0.0;
        self.min_open = true;
        self
    }
    /// Non-negative: `[0, +inf)`.
    pub fn non_negative(mut self) -> Self {
        self.min = 0.0;
        self.min_open = false;
        self
    }
    /// An input that must be connected: its start value is only a placeholder.
    pub fn no_start(mut self) -> Self {
        self.has_start = false;
        self
    }
    /// Make it an integer variable.
    pub fn integer(mut self) -> Self {
        self.ty = VarType::Integer;
        self
    }
    /// Make it a boolean variable, range `[0, 1]`.
    pub fn boolean(mut self) -> Self {
        self.ty = VarType::Boolean;
        self.min = 0.0;
        self.max = 1.0;
        self
    }
    /// Variability `Discrete`: changes only at sample instants.
    pub fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }
    /// Set the variability.
    pub fn variability(mut self, v: Variability) -> Self {
        self.variability = v;
        self
    }
    /// Declare the inputs this output depends on directly.
    pub fn feedthrough(mut self, inputs: &[usize]) -> Self {
        self.depends_on = inputs.iter().map(|&i| i as ValueRef).collect();
        self
    }

    /// Whether `x` is finite, of the right kind (whole, 0/1) and inside the allowed range.
    pub fn admits(&self, x: f64) -> bool {
        if x.is_nan() {
            return false;
        }
        let lo = if self.min_open { x > self.min } else { x >= self.min };
        let hi = if self.max_open { x < self.max } else { x <= self.max };
        let whole = match self.ty {
            VarType::Real => true,
            VarType::Integer => x.fract() == 0.0,
            VarType::Boolean => x == 0.0 || x == 1.0,
        };
        lo && hi && whole && x.is_finite()
    }

    /// Human-readable allowed range, e.g. `(0, inf)` or `[-3.84, 3.84]`, `integer in [1, inf)`.
    pub fn range_text(&self) -> String {
        let lo = if self.min_open { "(" } else { "[" };
        let hi = if self.max_open { ")" } else { "]" };
        let fmt = |x: f64| {
            if x == f64::INFINITY {
                "inf".to_string()
            } else if x == f64::NEG_INFINITY {
                "-inf".to_string()
            } else if self.ty == VarType::Integer && x.fract() == 0.0 {
                // exact, also beyond 2^53 (a UInt64's bound 2^64 is 18446744073709551616, not 1.8e19)
                format!("{}", x as i128)
            } else {
                format!("{x}")
            }
        };
        let lo = if self.min.is_infinite() { "(" } else { lo };
        let hi = if self.max.is_infinite() { ")" } else { hi };
        let kind = match self.ty {
            VarType::Real => "finite real",
            VarType::Integer => "integer",
            VarType::Boolean => return "boolean (0 or 1)".to_string(),
        };
        format!("{kind} in {lo}{}, {}{hi}", fmt(self.min), fmt(self.max))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_checked_with_open_and_closed_bounds() {
        let j = VarSpec::param("J", "kg.m2", 1.0).positive();
        assert!(j.admits(1e-9));
        assert!(!j.admits(0.0));
        assert!(!j.admits(-1.0));
        assert!(!j.admits(f64::NAN));
        assert!(!j.admits(f64::INFINITY));
        assert_eq!(j.range_text(), "finite real in (0, inf)");
        let n = VarSpec::param("ppr", "", 8000.0).integer().range(1.0, f64::INFINITY);
        assert!(n.admits(8000.0));
        assert!(!n.admits(8000.5));
        assert!(!n.admits(0.0));
        let b = VarSpec::param("on", "", 0.0).boolean();
        assert!(b.admits(1.0) && b.admits(0.0) && !b.admits(0.5));
        let s = VarSpec::param("tau_max", "N.m", 3.84).range(-10.0, 10.0);
        assert_eq!(s.range_text(), "finite real in [-10, 10]");
    }
}
