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

use std::fmt::Write;
use torsion_core::{BlockSpec, Causality, VarType, Variability};

/// Options that are not in the [`BlockSpec`].
pub struct ModelOptions<'a> {
    /// The FMI 2.0 `guid` / FMI 3.0 `instantiationToken`.
    pub guid: &'a str,
    /// Values by value reference (baked parameters and input starts; others ignored).
    pub values: &'a [f64],
    /// Sample time of a sampled block (the `DefaultExperiment` step size).
    pub sample_time: Option<f64>,
}

/// Escape text for an XML attribute value (also drops characters XML 1.0 forbids).
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\t' => out.push_str("&#9;"),
            '\r' => out.push_str("&#13;"),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

/// `xs:double` text that reads back to the same `f64` (shortest round-trip form).
pub fn real_text(x: f64) -> String {
    format!("{x:?}")
}

pub(crate) fn int_text(x: f64) -> Option<String> {
    (x.is_finite() && x >= i32::MIN as f64 && x <= i32::MAX as f64).then(|| format!("{}", x as i64))
}

/// SI base-unit exponents of the unit symbols torsion uses (kg, m, s, rad), for `BaseUnit`.
pub(crate) fn base_unit(unit: &str) -> Option<&'static str> {
    Some(match unit {
        "rad" => r#"rad="1""#,
        "rad/s" => r#"s="-1" rad="1""#,
        "rad/s2" => r#"s="-2" rad="1""#,
        "N.m" => r#"kg="1" m="2" s="-2""#,
        "kg.m2" => r#"kg="1" m="2""#,
        "N.m/rad" => r#"kg="1" m="2" s="-2" rad="-1""#,
        "N.m.s/rad" => r#"kg="1" m="2" s="-1" rad="-1""#,
        "N.m.s2/rad" => r#"kg="1" m="2" rad="-1""#,
        "s" => r#"s="1""#,
        "1/s" | "Hz" => r#"s="-1""#,
        "1" => "",
        _ => return None,
    })
}

pub(crate) fn causality_text(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

pub(crate) fn variability_text(v: Variability, ty: VarType) -> &'static str {
    match (v, ty) {
        (Variability::Fixed, _) => "fixed",
        (Variability::Tunable, _) => "tunable",
        (Variability::Discrete, _) => "discrete",
        (Variability::Continuous, VarType::Real) => "continuous",
        (Variability::Continuous, _) => "discrete",
    }
}

/// `UnitDefinitions` of every unit `spec` uses (SI `BaseUnit` exponents); the same in FMI 2.0 and 3.0.
pub(crate) fn unit_definitions(x: &mut String, spec: &BlockSpec) {
    let mut units: Vec<&str> = Vec::new();
    for v in &spec.vars {
        if !v.unit.is_empty() && !units.contains(&v.unit.as_ref()) {
            units.push(&v.unit);
        }
    }
    if !units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in &units {
            match base_unit(u) {
                Some(b) => {
                    let _ = writeln!(x, r#"    <Unit name="{}"><BaseUnit {b}/></Unit>"#, xml_escape(u));
                }
                None => {
                    let _ = writeln!(x, r#"    <Unit name="{}"/>"#, xml_escape(u));
                }
            }
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
}

/// `LogCategories` (the categories `SetDebugLogging` accepts); the same in FMI 2.0 and 3.0.
pub(crate) fn log_categories(x: &mut String) {
    let _ = writeln!(x, r#"  <LogCategories>"#);
    let _ = writeln!(
        x,
        r#"    <Category name="logStatusError" description="errors: illegal calls, bad arguments, block errors"/>"#
    );
    let _ = writeln!(x, r#"    <Category name="logAll" description="every call (when debug logging is on)"/>"#);
    let _ = writeln!(x, r#"  </LogCategories>"#);
}

/// The complete `modelDescription.xml`.
pub fn model_description(spec: &BlockSpec, opt: &ModelOptions) -> String {
    let mut x = String::new();
    let kind = xml_escape(&spec.kind);
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{kind}" guid="{}" description="{}" generationTool="{}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        xml_escape(opt.guid),
        xml_escape(&spec.description),
        xml_escape(crate::config::GENERATOR),
    );
    let mut flags = String::new();
    if spec.variable_step {
        flags.push_str(r#" canHandleVariableCommunicationStepSize="true""#);
    }
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{kind}"{flags} canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>"#
    );

    unit_definitions(&mut x, spec);
    log_categories(&mut x);

    if let Some(ts) = opt.sample_time {
        let _ = writeln!(x, r#"  <DefaultExperiment startTime="0.0" stepSize="{}"/>"#, real_text(ts));
    }

    let _ = writeln!(x, "  <ModelVariables>");
    for (vr, v) in spec.vars.iter().enumerate() {
        let _ = writeln!(x, "    <!-- index {} -->", vr + 1);
        let mut attrs = format!(
            r#"name="{}" valueReference="{vr}" causality="{}" variability="{}""#,
            xml_escape(&v.name),
            causality_text(v.causality),
            variability_text(v.variability, v.ty)
        );
        let with_start = matches!(v.causality, Causality::Parameter | Causality::Input);
        match v.causality {
            Causality::Parameter => attrs.push_str(r#" initial="exact""#),
            Causality::Output | Causality::Local => attrs.push_str(r#" initial="calculated""#),
            Causality::Input => {}
        }
        if !v.description.is_empty() {
            let _ = write!(attrs, r#" description="{}""#, xml_escape(&v.description));
        }
        let value = opt.values.get(vr).copied().unwrap_or(v.start);
        let mut ty_attrs = String::new();
        let element = match v.ty {
            VarType::Real => {
                if !v.unit.is_empty() {
                    let _ = write!(ty_attrs, r#" unit="{}""#, xml_escape(&v.unit));
                }
                if v.min.is_finite() {
                    let _ = write!(ty_attrs, r#" min="{}""#, real_text(v.min));
                }
                if v.max.is_finite() {
                    let _ = write!(ty_attrs, r#" max="{}""#, real_text(v.max));
                }
                if with_start {
                    let _ = write!(ty_attrs, r#" start="{}""#, real_text(value));
                }
                "Real"
            }
            VarType::Integer => {
                if let Some(m) = int_text(v.min) {
                    let _ = write!(ty_attrs, r#" min="{m}""#);
                }
                if let Some(m) = int_text(v.max) {
                    let _ = write!(ty_attrs, r#" max="{m}""#);
                }
                if with_start {
                    let s = int_text(value).unwrap_or_else(|| "0".into());
                    let _ = write!(ty_attrs, r#" start="{s}""#);
                }
                "Integer"
            }
            VarType::Boolean => {
                if with_start {
                    let _ = write!(ty_attrs, r#" start="{}""#, if value != 0.0 { "true" } else { "false" });
                }
                "Boolean"
            }
        };
        let _ = writeln!(x, "    <ScalarVariable {attrs}>");
        let _ = writeln!(x, "      <{element}{ty_attrs}/>");
        let _ = writeln!(x, "    </ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");

    let outputs: Vec<usize> =
        spec.vars.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output).map(|(i, _)| i).collect();
    let _ = writeln!(x, "  <ModelStructure>");
    if !outputs.is_empty() {
        let _ = writeln!(x, "    <Outputs>");
        for &i in &outputs {
            let deps: Vec<String> = spec.vars[i].depends_on.iter().map(|d| (d + 1).to_string()).collect();
            let _ = writeln!(x, r#"      <Unknown index="{}" dependencies="{}"/>"#, i + 1, deps.join(" "));
        }
        let _ = writeln!(x, "    </Outputs>");
        let _ = writeln!(x, "    <InitialUnknowns>");
        for &i in &outputs {
            let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, i + 1);
        }
        let _ = writeln!(x, "    </InitialUnknowns>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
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
        assert_eq!(int_text(3e9), None);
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
