//! FMI 3.0 arrays: runs of block variables that form one array variable with a
//! `Dimension` in `modelDescription.xml` (e.g. NMassChain's `J1 … Jn` → `J`).
//!
//! A run of consecutive value references forms an array when (all of):
//! - its names are `P1S, P2S, …, PnS` (`P` a non-empty prefix not ending in a
//!   digit, the index without leading zeros, `S` an empty suffix or one that
//!   starts with a non-digit), `n >= 2`;
//! - all elements have the same causality, variability, type, unit, range and
//!   direct-feedthrough dependencies, and they are not inputs (an FMI 3.0
//!   connection joins whole variables, and every input is connected on its own,
//!   e.g. Inertia's `tau1 … tau3`);
//! - the array name `PS` is not the name of another variable of the block.
//!
//! The array's value reference is the block value reference of its first
//! element; the other elements have no value reference of their own. Both the
//! exporter (`crate::model3`) and the binary (`crate::slave::Slave::expand`)
//! use [`groups`], so the two always agree. FMI 2.0 FMUs have no arrays.

use torsion_core::{BlockSpec, Causality, VarSpec};

/// One declared FMI 3.0 variable: block variables `first .. first + len`.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// The declared name (the array name, or the variable's own name for a scalar).
    pub name: String,
    /// Index (= value reference) of the first block variable; the declared value reference.
    pub first: usize,
    /// Number of block variables covered (1: a scalar).
    pub len: usize,
}

impl Group {
    /// `len > 1`: an array variable (`<Dimension start="len"/>`).
    pub fn is_array(&self) -> bool {
        self.len > 1
    }
}

/// `name` = prefix + index + suffix (module docs).
fn split_index(name: &str) -> Option<(&str, u32, &str)> {
    let b = name.as_bytes();
    let start = b.iter().position(|c| c.is_ascii_digit())?;
    if start == 0 || b[start] == b'0' {
        return None;
    }
    let end = b[start..].iter().position(|c| !c.is_ascii_digit()).map_or(b.len(), |p| start + p);
    let idx = name[start..end].parse().ok()?;
    Some((&name[..start], idx, &name[end..]))
}

fn same_kind(a: &VarSpec, b: &VarSpec) -> bool {
    a.causality == b.causality
        && a.variability == b.variability
        && a.ty == b.ty
        && a.unit == b.unit
        && a.min.to_bits() == b.min.to_bits()
        && a.max.to_bits() == b.max.to_bits()
        && a.min_open == b.min_open
        && a.max_open == b.max_open
        && a.depends_on == b.depends_on
}

/// The declared variables of `spec` in value-reference order (module docs).
pub fn groups(spec: &BlockSpec) -> Vec<Group> {
    let vars = &spec.vars;
    let mut out: Vec<Group> = Vec::new();
    let mut i = 0;
    while i < vars.len() {
        let mut len = 1;
        let split = if vars[i].causality == Causality::Input { None } else { split_index(&vars[i].name) };
        if let Some((p, 1, s)) = split {
            while i + len < vars.len() {
                let v = &vars[i + len];
                match split_index(&v.name) {
                    Some((p2, k, s2)) if p2 == p && s2 == s && k as usize == len + 1 && same_kind(&vars[i], v) => {
                        len += 1
                    }
                    _ => break,
                }
            }
            let name = format!("{p}{s}");
            let clash = vars.iter().any(|v| v.name == name) || out.iter().any(|g| g.name == name);
            if len >= 2 && !clash {
                out.push(Group { name, first: i, len });
                i += len;
                continue;
            }
            len = 1;
        }
        out.push(Group { name: vars[i].name.to_string(), first: i, len });
        i += len;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use torsion_blocks::{create, Arg, Args};

    #[test]
    fn names_split_into_prefix_index_suffix() {
        assert_eq!(split_index("J12"), Some(("J", 12, "")));
        assert_eq!(split_index("phi3_0"), Some(("phi", 3, "_0")));
        assert_eq!(split_index("w_r1"), Some(("w_r", 1, "")));
        assert_eq!(split_index("x01"), None);
        assert_eq!(split_index("1x"), None);
        assert_eq!(split_index("tau_m"), None);
    }

    #[test]
    fn a_four_mass_chain_has_arrays_and_every_other_kind_only_scalars() {
        let mut args = Args::new();
        args.insert("n".into(), Arg::Num(4.0));
        let chain = create("NMassChain", &args).unwrap();
        let g = groups(chain.spec());
        let arr: Vec<(&str, usize)> = g.iter().filter(|g| g.is_array()).map(|g| (g.name.as_str(), g.len)).collect();
        assert!(arr.contains(&("J", 4)) && arr.contains(&("K", 3)) && arr.contains(&("w", 4)), "{arr:?}");
        assert!(arr.contains(&("phi", 4)) && arr.contains(&("phi_0", 4)) && arr.contains(&("tau_s", 3)), "{arr:?}");
        // the groups cover every variable once, in order
        let covered: usize = g.iter().map(|g| g.len).sum();
        assert_eq!(covered, chain.spec().vars.len());
        assert!(g.windows(2).all(|w| w[0].first + w[0].len == w[1].first));
        for k in torsion_blocks::kinds().iter().filter(|k| k.kind != "NMassChain") {
            let Ok(b) = create(k.kind, &Args::new()) else { continue };
            assert!(groups(b.spec()).iter().all(|g| !g.is_array()), "{}", k.kind);
        }
    }
}
