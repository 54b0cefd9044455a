//! The static description of a block kind: its variable table and capabilities.

use crate::var::{Causality, ValueRef, VarSpec};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::sync::OnceLock;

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
    /// The value references ordered by name, for [`BlockSpec::vr`] on large tables.
    #[serde(skip)]
    by_name: ByName,
}

/// The value references of a table ordered by variable name (stable: the first of equal names
/// first), built on the first name lookup of a table longer than [`BlockSpec::SCAN_MAX`]. Not
/// part of the spec's value: equal whatever its state, not serialized. A lookup checks the name
/// it finds, so an index older than an edit of the (public) table can only miss, never mislead.
#[derive(Clone, Default)]
struct ByName(OnceLock<Box<[ValueRef]>>);

impl PartialEq for ByName {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for ByName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.get().is_some() { "indexed" } else { "not indexed" })
    }
}

impl BlockSpec {
    /// A variable-step block kind with its variable table (checked by [`BlockSpec::validate`]
    /// in debug builds).
    pub fn new(kind: &'static str, description: &'static str, vars: Vec<VarSpec>) -> Self {
        let spec = Self::from_parts(Cow::Borrowed(kind), Cow::Borrowed(description), vars, true);
        debug_assert_eq!(spec.validate(), Ok(()));
        spec
    }
    /// A spec from its parts, unchecked (an imported table: call [`BlockSpec::validate`]).
    pub fn from_parts(
        kind: Cow<'static, str>,
        description: Cow<'static, str>,
        vars: Vec<VarSpec>,
        variable_step: bool,
    ) -> Self {
        BlockSpec { kind, description, vars, variable_step, by_name: ByName::default() }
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

    /// Tables up to this length are scanned by [`BlockSpec::vr`]; longer ones are indexed.
    pub const SCAN_MAX: usize = 32;

    /// Value reference of the variable called `name` (the first, were names not unique). A table
    /// of more than [`BlockSpec::SCAN_MAX`] variables is ordered by name once (n log n) and
    /// searched by bisection (log n per lookup: a description setting every variable of an FMU of
    /// 300 000 is linear-logarithmic, not quadratic); a name it does not find is looked for by a
    /// scan, so the answer is the scan's however the table was edited since.
    pub fn vr(&self, name: &str) -> Option<ValueRef> {
        let scan = || self.vars.iter().position(|v| probe(v.name == name)).map(|i| i as ValueRef);
        if self.vars.len() <= Self::SCAN_MAX {
            return scan();
        }
        let order = self.by_name.0.get_or_init(|| {
            let mut o: Vec<ValueRef> = (0..self.vars.len() as ValueRef).collect();
            o.sort_by(|&a, &b| self.vars[a as usize].name.cmp(&self.vars[b as usize].name));
            o.into()
        });
        let name_of = |i: ValueRef| self.vars.get(i as usize).map(|v| v.name.as_ref());
        let k = order.partition_point(|&i| probe(name_of(i).is_some_and(|n| n < name)));
        match order.get(k) {
            Some(&i) if name_of(i) == Some(name) => Some(i),
            _ => scan(),
        }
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

/// One name comparison of [`BlockSpec::vr`] (counted in unit tests, which assert the work).
#[inline(always)]
fn probe(b: bool) -> bool {
    #[cfg(test)]
    tests::PROBES.with(|p| p.set(p.get() + 1));
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    thread_local! {
        pub(super) static PROBES: Cell<u64> = const { Cell::new(0) };
    }

    fn probes() -> u64 {
        PROBES.with(|p| p.replace(0))
    }

    /// `n` parameters named in an order other than their value references'.
    fn table(n: usize) -> BlockSpec {
        let vars = (0..n).map(|i| VarSpec::param(format!("p{}", (i * 7919) % n), "", 0.0)).collect();
        BlockSpec::from_parts(Cow::Borrowed("Big"), Cow::Borrowed(""), vars, true)
    }

    /// Looking every variable up costs at most ⌈log₂(n + 1)⌉ comparisons each (the sort is
    /// n log n once), so a description that sets every variable of a large FMU by name is
    /// linear-logarithmic (the scan cost n/2 each: 4.5·10¹⁰ comparisons for all of 300 000).
    #[test]
    fn every_name_of_a_large_table_is_found_in_logarithmic_comparisons() {
        for n in [BlockSpec::SCAN_MAX + 1, 1_000, 64_000] {
            let spec = table(n);
            let bound = (n as f64 + 1.0).log2().ceil() as u64 + 1;
            probes();
            for (i, v) in spec.vars.iter().enumerate() {
                assert_eq!(spec.vr(&v.name), Some(i as ValueRef));
            }
            let per = probes() as f64 / n as f64;
            assert!(per <= bound as f64, "n = {n}: {per} comparisons per lookup, bound {bound}");
        }
        // A small table is scanned, as before.
        let small = table(5);
        probes();
        assert_eq!(small.vr("p0"), Some(0));
        assert_eq!(probes(), 1);
    }

    /// The index is built on the first lookup; an edit of the public table afterwards (a rename,
    /// a push, a swap) gets the answer of a scan, never a stale value reference.
    #[test]
    fn a_table_edited_after_its_first_lookup_answers_as_a_scan() {
        let mut spec = table(100);
        assert_eq!(spec.vr("p0"), Some(0));
        let scan = |s: &BlockSpec, name: &str| s.vars.iter().position(|v| v.name == name).map(|i| i as ValueRef);
        spec.vars[3].name = Cow::Borrowed("renamed");
        spec.vars.push(VarSpec::param("added", "", 0.0));
        spec.vars.swap(10, 20);
        let old3 = format!("p{}", (3 * 7919) % 100);
        for name in ["renamed", "added", "p0", old3.as_str(), "nothing"] {
            assert_eq!(spec.vr(name), scan(&spec, name), "{name}");
        }
        for v in spec.vars.clone() {
            assert_eq!(spec.vr(&v.name), scan(&spec, &v.name), "{}", v.name);
        }
        // The index is no part of the value.
        assert_eq!(spec, spec.clone());
        assert_eq!(table(100), {
            let t = table(100);
            t.vr("p1");
            t
        });
    }
}
