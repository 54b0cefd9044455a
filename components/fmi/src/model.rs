//! `modelDescription.xml` (FMI 2.0 Co-Simulation) from a block's [`BlockSpec`].
//!
//! Mapping of the variable table (value reference = the block's vr; `ModelVariables`
//! are written in vr order, so the 1-based index of vr `k` is `k + 1`):
//!
//! | torsion                     | FMI 2.0                                                        |
//! |-----------------------------|----------------------------------------------------------------|
//! | parameter, fixed / tunable  | `causality="parameter" variability="fixed"/"tunable" initial="exact"`, `start` = baked value |
//! | input                       | `causality="input"`, `start` = baked or default value (FMI requires one) |
//! | output                      | `causality="output" initial="calculated"`, no `start`           |
//! | local                       | `causality="local" initial="calculated"`, no `start`            |
//! | Integer / Boolean continuous| `variability="discrete"` (FMI 2.0: only Real may be continuous) |
//! | range `(0, inf)`            | `min="0"` (FMI bounds are inclusive; the binary still rejects 0) |
//!
//! `ModelStructure/Outputs` lists every output with `dependencies` = the indices of
//! the inputs in its `depends_on` (empty = state only). `InitialUnknowns` lists
//! every output (all have `initial="calculated"`) without `dependencies`, i.e.
//! "depends on all knowns" (inputs and parameters): the initial state of most
//! blocks is computed from parameters.
#![forbid(unsafe_code)]

use torsion_core::{BlockSpec, Causality, VarSpec, VarType, Variability};
use torsion_fmi_schema::{self as schema, FmiVersion};
pub use torsion_fmi_schema::{real_text, xml_escape};

/// Options that are not in the [`BlockSpec`].
pub struct ModelOptions<'a> {
    /// The FMI 2.0 `guid` / FMI 3.0 `instantiationToken`.
    pub guid: &'a str,
    /// Values by value reference (baked parameters and input starts; others ignored).
    pub values: &'a [f64],
    /// Sample time of a sampled block (the `DefaultExperiment` step size).
    pub sample_time: Option<f64>,
}

pub(crate) fn int_value(x: f64) -> Option<schema::Value> {
    (x.is_finite() && x >= i32::MIN as f64 && x <= i32::MAX as f64).then_some(schema::Value::Int(x as i64))
}

/// SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) of the unit symbols torsion uses, for `BaseUnit`.
pub(crate) fn base_unit(unit: &str) -> Option<[i32; 8]> {
    Some(match unit {
        "rad" => [0, 0, 0, 0, 0, 0, 0, 1],
        "rad/s" => [0, 0, -1, 0, 0, 0, 0, 1],
        "rad/s2" => [0, 0, -2, 0, 0, 0, 0, 1],
        "N.m" => [1, 2, -2, 0, 0, 0, 0, 0],
        "kg.m2" => [1, 2, 0, 0, 0, 0, 0, 0],
        "N.m/rad" => [1, 2, -2, 0, 0, 0, 0, -1],
        "N.m.s/rad" => [1, 2, -1, 0, 0, 0, 0, -1],
        "N.m.s2/rad" => [1, 2, 0, 0, 0, 0, 0, -1],
        "s" => [0, 0, 1, 0, 0, 0, 0, 0],
        "1/s" | "Hz" => [0, 0, -1, 0, 0, 0, 0, 0],
        "1" => [0; 8],
        _ => return None,
    })
}

pub(crate) fn causality(c: Causality) -> schema::Causality {
    match c {
        Causality::Parameter => schema::Causality::Parameter,
        Causality::Input => schema::Causality::Input,
        Causality::Output => schema::Causality::Output,
        Causality::Local => schema::Causality::Local,
    }
}

pub(crate) fn variability(v: Variability, ty: VarType) -> schema::Variability {
    match (v, ty) {
        (Variability::Fixed, _) => schema::Variability::Fixed,
        (Variability::Tunable, _) => schema::Variability::Tunable,
        (Variability::Discrete, _) => schema::Variability::Discrete,
        (Variability::Continuous, VarType::Real) => schema::Variability::Continuous,
        (Variability::Continuous, _) => schema::Variability::Discrete,
    }
}

/// `initial`: `exact` for parameters, `calculated` for outputs and locals, none for inputs.
pub(crate) fn initial(c: Causality) -> Option<schema::Initial> {
    match c {
        Causality::Parameter => Some(schema::Initial::Exact),
        Causality::Output | Causality::Local => Some(schema::Initial::Calculated),
        Causality::Input => None,
    }
}

/// The variable attributes of block variable `v` in schema form: the variable with type,
/// causality, variability, initial, unit and range (no start, no description).
pub(crate) fn variable(name: &str, vr: u32, v: &VarSpec) -> schema::Variable {
    let ty = match v.ty {
        VarType::Real => schema::VarType::Float64,
        VarType::Integer => schema::VarType::Int32,
        VarType::Boolean => schema::VarType::Boolean,
    };
    let mut s = schema::Variable::new(name, vr, ty);
    s.causality = causality(v.causality);
    s.variability_attr = Some(variability(v.variability, v.ty));
    s.initial = initial(v.causality);
    match v.ty {
        VarType::Real => {
            s.attrs.unit = (!v.unit.is_empty()).then(|| v.unit.to_string());
            s.attrs.min = v.min.is_finite().then_some(schema::Value::Float(v.min));
            s.attrs.max = v.max.is_finite().then_some(schema::Value::Float(v.max));
        }
        VarType::Integer => {
            s.attrs.min = int_value(v.min);
            s.attrs.max = int_value(v.max);
        }
        VarType::Boolean => {}
    }
    s
}

/// The start value of block variable `v` with value `x`.
pub(crate) fn start(v: &VarSpec, x: f64) -> schema::Value {
    match v.ty {
        VarType::Real => schema::Value::Float(x),
        VarType::Integer => int_value(x).unwrap_or(schema::Value::Int(0)),
        VarType::Boolean => schema::Value::Bool(x != 0.0),
    }
}

/// `UnitDefinitions` of every unit `spec` uses, in order of first use (SI `BaseUnit` exponents); the same in FMI 2.0 and 3.0.
pub(crate) fn unit_definitions(spec: &BlockSpec) -> Vec<schema::Unit> {
    let mut units: Vec<schema::Unit> = Vec::new();
    for v in &spec.vars {
        if !v.unit.is_empty() && !units.iter().any(|u| u.name == v.unit) {
            units.push(schema::Unit {
                name: v.unit.to_string(),
                base_unit: base_unit(&v.unit).map(|exponents| schema::BaseUnit { exponents, ..Default::default() }),
                display_units: Vec::new(),
            });
        }
    }
    units
}

/// `LogCategories` (the categories `SetDebugLogging` accepts); the same in FMI 2.0 and 3.0.
pub(crate) fn log_categories() -> Vec<schema::LogCategory> {
    [
        ("logStatusError", "errors: illegal calls, bad arguments, block errors"),
        ("logAll", "every call (when debug logging is on)"),
    ]
    .into_iter()
    .map(|(n, d)| schema::LogCategory { name: n.into(), description: Some(d.into()) })
    .collect()
}

/// The root attributes, units, log categories and default experiment shared by FMI 2.0 and 3.0.
pub(crate) fn skeleton(spec: &BlockSpec, opt: &ModelOptions, fmi: FmiVersion) -> schema::ModelDescription {
    schema::ModelDescription {
        fmi_version: fmi,
        model_name: spec.kind.to_string(),
        token: opt.guid.to_string(),
        description: Some(spec.description.to_string()),
        generation_tool: Some(crate::config::GENERATOR.to_string()),
        variable_naming_convention: Some("flat".into()),
        units: unit_definitions(spec),
        log_categories: log_categories(),
        default_experiment: opt.sample_time.map(|ts| schema::DefaultExperiment {
            start_time: Some(0.0),
            step_size: Some(ts),
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// The FMI 2.0 model description of a block.
pub fn description2(spec: &BlockSpec, opt: &ModelOptions) -> schema::ModelDescription {
    let mut md = skeleton(spec, opt, FmiVersion::Fmi2);
    md.number_of_event_indicators = Some(0);
    let mut cs = schema::Interface::new(schema::InterfaceKind::CoSimulation, spec.kind.to_string());
    cs.can_handle_variable_communication_step_size = spec.variable_step;
    cs.can_not_use_memory_management_functions = true;
    cs.can_get_and_set_fmu_state = true;
    cs.can_serialize_fmu_state = true;
    md.interfaces.push(cs);
    for (vr, v) in spec.vars.iter().enumerate() {
        let mut s = variable(&v.name, vr as u32, v);
        s.description = (!v.description.is_empty()).then(|| v.description.to_string());
        if matches!(v.causality, Causality::Parameter | Causality::Input) {
            s.start = vec![start(v, opt.values.get(vr).copied().unwrap_or(v.start))];
        }
        md.variables.push(s);
    }
    let outputs = spec.vars.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output);
    for (vr, v) in outputs {
        md.model_structure.outputs.push(schema::Unknown {
            value_reference: vr as u32,
            dependencies: Some(v.depends_on.clone()),
            dependencies_kind: None,
        });
        md.model_structure.initial_unknowns.push(schema::Unknown { value_reference: vr as u32, ..Default::default() });
    }
    md
}

/// The complete `modelDescription.xml`.
pub fn model_description(spec: &BlockSpec, opt: &ModelOptions) -> String {
    schema::write(&description2(spec, opt))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use torsion_core::VarSpec;

    #[test]
    fn escaping_and_numbers() {
        assert_eq!(xml_escape(r#"a<b & "c" 'd'>"#), "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;");
        assert_eq!(real_text(1.0), "1.0");
        assert_eq!(real_text(f64::MAX).parse::<f64>().unwrap(), f64::MAX);
        assert_eq!(real_text(0.1 + 0.2).parse::<f64>().unwrap(), 0.1 + 0.2);
        assert_eq!(int_value(3e9), None);
    }

    /// A parameter, an input, a feedthrough output and an integer state output (also for `crate::model3`).
    pub(crate) fn sample_vars() -> Vec<VarSpec> {
        vec![
            VarSpec::param("k", "1", 2.0).positive(),
            VarSpec::input("u", "N.m", 0.0),
            VarSpec::output("y", "N.m").feedthrough(&[1]),
            VarSpec::output("n", "").integer(),
        ]
    }

    #[test]
    fn indices_are_positions_not_value_references() {
        let spec = BlockSpec::new("T", "test", sample_vars());
        let xml =
            model_description(&spec, &ModelOptions { guid: "{g}", values: &[3.0, 0.5, 0.0, 0.0], sample_time: None });
        assert!(xml.contains(r#"<Unknown index="3" dependencies="2"/>"#), "{xml}");
        assert!(xml.contains(r#"<Unknown index="4" dependencies=""/>"#));
        assert!(xml.contains(r#"<Real unit="1" min="0.0" start="3.0"/>"#));
        assert!(xml
            .contains(r#"name="n" valueReference="3" causality="output" variability="discrete" initial="calculated""#));
        assert!(xml.contains("canHandleVariableCommunicationStepSize=\"true\""));
        assert!(!xml.contains("=\"false\""));
    }
}
