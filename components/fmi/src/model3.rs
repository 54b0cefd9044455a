//! `modelDescription.xml` for FMI 3.0 Co-Simulation from a block's [`BlockSpec`].
//!
//! The mapping is that of FMI 2.0 ([`crate::model`]) with the FMI 3.0 names:
//!
//! | torsion                      | FMI 3.0                                                        |
//! |------------------------------|----------------------------------------------------------------|
//! | GUID of the configuration    | `instantiationToken`                                           |
//! | simulation time              | `<Float64 name="time" causality="independent">`, value reference = number of block variables (read-only) |
//! | Real / Integer / Boolean     | `<Float64>` / `<Int32>` / `<Boolean>`                          |
//! | run `J1 … Jn` ([`crate::arrays`]) | one array variable `J` with `<Dimension start="n"/>`, value reference of `J1`, `start` a list |
//! | direct feedthrough           | `ModelStructure/Output dependencies` = value references of the inputs (`""` = state only) |
//! | every output                 | `ModelStructure/InitialUnknown` (depends on all knowns)         |
//! | continuous block             | `canHandleVariableCommunicationStepSize="true"`                 |
//! | sampled block (Ts)           | `fixedInternalStepSize` = `DefaultExperiment stepSize` = Ts     |
//!
//! `CoSimulation` also declares `canGetAndSetFMUState`, `canSerializeFMUState`
//! and `hasEventMode="false"`; everything else keeps its default (false).

use crate::arrays::groups;
use crate::model::{skeleton, start, variable, ModelOptions};
use torsion_core::{BlockSpec, Causality};
use torsion_fmi_schema::{self as schema, FmiVersion};

/// The FMI 3.0 model description of a block.
pub fn description3(spec: &BlockSpec, opt: &ModelOptions) -> schema::ModelDescription {
    let mut md = skeleton(spec, opt, FmiVersion::Fmi3);
    let mut cs = schema::Interface::new(schema::InterfaceKind::CoSimulation, spec.kind.to_string());
    match opt.sample_time {
        Some(ts) => cs.fixed_internal_step_size = Some(ts),
        None => cs.can_handle_variable_communication_step_size = spec.variable_step,
    }
    cs.can_get_and_set_fmu_state = true;
    cs.can_serialize_fmu_state = true;
    cs.has_event_mode = Some(false);
    md.interfaces.push(cs);

    let gs = groups(spec);
    // block vr → declared value reference (an array's elements map to the array)
    let mut declared = vec![0u32; spec.vars.len()];
    for g in &gs {
        for k in 0..g.len {
            declared[g.first + k] = g.first as u32;
        }
    }
    let mut time = schema::Variable::new("time", spec.vars.len() as u32, schema::VarType::Float64);
    time.causality = schema::Causality::Independent;
    time.variability_attr = Some(schema::Variability::Continuous);
    time.description = Some("simulation time (read-only)".into());
    md.variables.push(time);
    for g in &gs {
        let v = &spec.vars[g.first];
        let mut s = variable(&g.name, g.first as u32, v);
        let last = &spec.vars[g.first + g.len - 1];
        let description = if g.is_array() && !v.description.is_empty() {
            format!("{}: {} … {}: {}", v.name, v.description, last.name, last.description)
        } else if g.is_array() {
            format!("{} … {}", v.name, last.name)
        } else {
            v.description.to_string()
        };
        s.description = (!description.is_empty()).then_some(description);
        if matches!(v.causality, Causality::Parameter | Causality::Input) {
            s.start = (g.first..g.first + g.len)
                .map(|i| start(v, opt.values.get(i).copied().unwrap_or(spec.vars[i].start)))
                .collect();
        }
        if g.is_array() {
            s.dimensions = vec![schema::Dimension::Fixed(g.len as u64)];
        }
        md.variables.push(s);
    }
    let outputs: Vec<_> = gs.iter().filter(|g| spec.vars[g.first].causality == Causality::Output).collect();
    for g in &outputs {
        let mut deps: Vec<u32> = spec.vars[g.first].depends_on.iter().map(|&d| declared[d as usize]).collect();
        deps.dedup();
        md.model_structure.outputs.push(schema::Unknown {
            value_reference: g.first as u32,
            dependencies: Some(deps),
            dependencies_kind: None,
        });
        md.model_structure
            .initial_unknowns
            .push(schema::Unknown { value_reference: g.first as u32, ..Default::default() });
    }
    md
}

/// The complete FMI 3.0 `modelDescription.xml`.
pub fn model_description3(spec: &BlockSpec, opt: &ModelOptions) -> String {
    schema::write(&description3(spec, opt))
}

#[cfg(test)]
mod tests {
    use super::*;
    use torsion_core::VarSpec;

    #[test]
    fn fmi3_names_value_references_and_dependencies() {
        let mut vars = crate::model::tests::sample_vars();
        vars.extend([VarSpec::param("J1", "kg.m2", 1.0), VarSpec::param("J2", "kg.m2", 1.0)]);
        let spec = BlockSpec::new("T", "test", vars);
        let xml = model_description3(
            &spec,
            &ModelOptions { guid: "{g}", values: &[3.0, 0.5, 0.0, 0.0, 1.0, 2.5], sample_time: None },
        );
        assert!(xml.contains(r#"fmiVersion="3.0""#) && xml.contains(r#"instantiationToken="{g}""#), "{xml}");
        assert!(xml.contains(r#"<Float64 name="time" valueReference="6" causality="independent""#), "{xml}");
        assert!(xml.contains(r#"<Output valueReference="2" dependencies="1"/>"#), "{xml}");
        assert!(xml.contains(r#"<Output valueReference="3" dependencies=""/>"#), "{xml}");
        assert!(xml.contains(r#"<InitialUnknown valueReference="2"/>"#));
        assert!(
            xml.contains(r#"<Int32 name="n" valueReference="3" causality="output" variability="discrete""#),
            "{xml}"
        );
        assert!(xml.contains(r#"name="J" valueReference="4""#) && xml.contains(r#"start="1.0 2.5">"#), "{xml}");
        assert!(xml.contains(r#"<Dimension start="2"/>"#));
        assert!(
            xml.contains(r#"canHandleVariableCommunicationStepSize="true""#) && xml.contains(r#"hasEventMode="false""#)
        );
        let sampled = model_description3(
            &spec.clone().sampled(),
            &ModelOptions { guid: "{g}", values: &[], sample_time: Some(1e-3) },
        );
        assert!(sampled.contains(r#"fixedInternalStepSize="0.001""#), "{sampled}");
        assert!(!sampled.contains("canHandleVariableCommunicationStepSize"));
    }
}
