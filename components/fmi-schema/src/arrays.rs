//! FMI 3 arrays: the extents of an array variable and the names of its elements.
//!
//! An array variable (`<Dimension>` children) has extents from `<Dimension start="n"/>` or from
//! the start value of the structural parameter (or constant) a `<Dimension valueReference="vr"/>`
//! names (FMI 3.0.2 §2.4.7.2). torsion addresses its elements 1-based, row-major, as Modelica and
//! SSP connectors do: `x[1]`, `x[2]`, …; `A[1,1]`, `A[1,2]`, … The import (`torsion-fmu`) and
//! SSP (`torsion-ssp`) both name elements with [`element_name`].

use crate::{Causality, Dimension, Value, Variability, Variable};
use std::collections::HashMap;

/// The most elements an array variable may have (each element becomes a variable of torsion's table).
pub const MAX_ARRAY_ELEMENTS: u64 = 1 << 20;

/// The variables of `vars` by value reference (to resolve `<Dimension valueReference>`).
pub fn by_value_reference(vars: &[Variable]) -> HashMap<u32, &Variable> {
    vars.iter().map(|v| (v.value_reference, v)).collect()
}

/// The extents of array `v`: `<Dimension start>`, or the start value of the structural
/// parameter (or constant) a `<Dimension valueReference>` names.
pub fn extents(v: &Variable, by_vr: &HashMap<u32, &Variable>) -> Result<Vec<u64>, String> {
    v.dimensions
        .iter()
        .map(|d| match *d {
            Dimension::Fixed(n) => Ok(n),
            Dimension::Parameter(vr) => {
                let Some(p) = by_vr.get(&vr) else {
                    return Err(format!("its <Dimension valueReference=\"{vr}\"> names no variable"));
                };
                let structural =
                    p.causality == Causality::StructuralParameter || p.variability() == Variability::Constant;
                if !p.ty.is_integer() || p.is_array() || !structural {
                    return Err(format!(
                        "its <Dimension valueReference=\"{vr}\"> names '{}', which is not a scalar integer \
                         structural parameter or constant",
                        p.name
                    ));
                }
                match p.start.first() {
                    Some(Value::Int(n)) if *n >= 0 => Ok(*n as u64),
                    Some(Value::UInt(n)) => Ok(*n),
                    _ => Err(format!("its extent, the structural parameter '{}', has no start value >= 0", p.name)),
                }
            }
        })
        .collect()
}

/// The name of element `k` (row-major, 0-based) of array `name` with extents `ext`: `name[i,j,…]`, 1-based.
pub fn element_name(name: &str, ext: &[u64], mut k: u64) -> String {
    let mut idx = vec![0u64; ext.len()];
    for (i, &e) in ext.iter().enumerate().rev() {
        idx[i] = k % e + 1;
        k /= e;
    }
    let idx: Vec<String> = idx.iter().map(u64::to_string).collect();
    format!("{name}[{}]", idx.join(","))
}

/// The extents and the number of elements of `v` (a scalar: no extents, 1 element), checked:
/// at least one and at most [`MAX_ARRAY_ELEMENTS`] elements, and a `start` of one value or one
/// per element. `Err` says why the array cannot be used.
pub fn shape(v: &Variable, by_vr: &HashMap<u32, &Variable>) -> Result<(Vec<u64>, u64), String> {
    if !v.is_array() {
        return Ok((Vec::new(), 1));
    }
    let ext = extents(v, by_vr)?;
    let n = ext.iter().try_fold(1u64, |a, &e| a.checked_mul(e)).unwrap_or(u64::MAX);
    if n == 0 {
        Err("it is an array with no elements (an extent is 0)".to_string())
    } else if n > MAX_ARRAY_ELEMENTS {
        Err(format!("it is an array of {n} elements, more than the limit of {MAX_ARRAY_ELEMENTS}"))
    } else if v.start.len() > 1 && v.start.len() as u64 != n {
        Err(format!("its start gives {} values for {n} elements", v.start.len()))
    } else {
        Ok((ext, n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_are_named_one_based_row_major() {
        assert_eq!(element_name("x", &[3], 0), "x[1]");
        assert_eq!(element_name("x", &[3], 2), "x[3]");
        let names: Vec<String> = (0..6).map(|k| element_name("A", &[2, 3], k)).collect();
        assert_eq!(names, ["A[1,1]", "A[1,2]", "A[1,3]", "A[2,1]", "A[2,2]", "A[2,3]"]);
    }

    #[test]
    fn extents_come_from_start_or_a_structural_parameter() {
        let md = crate::read(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="4"/>
    <Float64 name="x" valueReference="2" causality="output"><Dimension start="2"/><Dimension valueReference="1"/></Float64>
    <Float64 name="p" valueReference="3" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="y" valueReference="4" causality="output"><Dimension valueReference="3"/></Float64>
    <Float64 name="z" valueReference="5" causality="parameter" variability="fixed" start="1 2"><Dimension start="3"/></Float64>
    <Float64 name="big" valueReference="6" causality="output"><Dimension start="1048577"/></Float64>
  </ModelVariables>
</fmiModelDescription>"#,
        )
        .unwrap();
        let by_vr = by_value_reference(&md.variables);
        assert_eq!(shape(&md.variables[1], &by_vr), Ok((vec![2, 4], 8)));
        assert!(shape(&md.variables[3], &by_vr)
            .unwrap_err()
            .contains("names 'p', which is not a scalar integer structural parameter"));
        assert!(shape(&md.variables[4], &by_vr).unwrap_err().contains("2 values for 3 elements"));
        assert!(shape(&md.variables[5], &by_vr)
            .unwrap_err()
            .contains("1048577 elements, more than the limit of 1048576"));
        assert_eq!(shape(&md.variables[0], &by_vr), Ok((vec![], 1)));
    }
}
