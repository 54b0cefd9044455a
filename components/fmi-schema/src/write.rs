//! [`ModelDescription`] → `modelDescription.xml`: the one writer.
//!
//! Layout: UTF-8, two spaces per level, one element per line, attributes in a fixed order (the
//! common ones first, then those of the type); FMI 2 variables are preceded by a comment with
//! their 1-based index (what `ModelStructure` refers to). Numbers: floats in the shortest text
//! that reads back to the same `f64` (`1.0`, `0.001`, `INF`), integers exact. Attributes that are
//! `None` (flags: `false`) are left out; `hasEventMode` is written whenever it is `Some`.
//! [`crate::read()`] of the text gives back the description (positions aside).

use crate::model::*;
use crate::FmiVersion;
use std::fmt::Write;

/// Escape text for an XML attribute value (also drops the control characters XML 1.0 forbids).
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

/// `xs:double` text that reads back to the same `f64` (shortest round-trip form; `INF`, `-INF`, `NaN`).
pub fn real_text(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        (if x > 0.0 { "INF" } else { "-INF" }).into()
    } else {
        format!("{x:?}")
    }
}

/// The attribute text of a value.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::Float(x) => real_text(*x),
        Value::Int(x) => x.to_string(),
        Value::UInt(x) => x.to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Str(s) => s.clone(),
        Value::Bytes(b) => b.iter().map(|x| format!("{x:02x}")).collect(),
    }
}

struct Attrs(String);

impl Attrs {
    fn s(&mut self, name: &str, v: Option<&str>) -> &mut Self {
        if let Some(v) = v {
            let _ = write!(self.0, r#" {name}="{}""#, xml_escape(v));
        }
        self
    }
    fn raw(&mut self, name: &str, v: Option<String>) -> &mut Self {
        if let Some(v) = v {
            let _ = write!(self.0, r#" {name}="{v}""#);
        }
        self
    }
    fn flag(&mut self, name: &str, b: bool) -> &mut Self {
        if b {
            let _ = write!(self.0, r#" {name}="true""#);
        }
        self
    }
    fn real(&mut self, name: &str, x: Option<f64>) -> &mut Self {
        self.raw(name, x.map(real_text))
    }
    fn value(&mut self, name: &str, v: &Option<Value>) -> &mut Self {
        self.raw(name, v.as_ref().map(|v| xml_escape(&value_text(v))))
    }
}

fn attrs() -> Attrs {
    Attrs(String::new())
}

/// The complete `modelDescription.xml` of `md`.
pub fn write(md: &ModelDescription) -> String {
    let v = md.fmi_version;
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let mut a = attrs();
    a.s("fmiVersion", Some(v.label()))
        .s("modelName", Some(&md.model_name))
        .s(v.token_attribute(), Some(&md.token))
        .s("description", md.description.as_deref())
        .s("author", md.author.as_deref())
        .s("version", md.version.as_deref())
        .s("generationTool", md.generation_tool.as_deref())
        .s("generationDateAndTime", md.generation_date_and_time.as_deref())
        .s("variableNamingConvention", md.variable_naming_convention.as_deref())
        .raw("numberOfEventIndicators", md.number_of_event_indicators.map(|n| n.to_string()));
    let _ = writeln!(x, "<fmiModelDescription{}>", a.0);
    for kind in [InterfaceKind::ModelExchange, InterfaceKind::CoSimulation, InterfaceKind::ScheduledExecution] {
        if let Some(i) = md.interface(kind) {
            interface(&mut x, v, i);
        }
    }
    if !md.units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in &md.units {
            unit(&mut x, u);
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    if !md.types.is_empty() {
        let _ = writeln!(x, "  <TypeDefinitions>");
        for t in &md.types {
            type_def(&mut x, v, t);
        }
        let _ = writeln!(x, "  </TypeDefinitions>");
    }
    if !md.log_categories.is_empty() {
        let _ = writeln!(x, "  <LogCategories>");
        for c in &md.log_categories {
            let mut a = attrs();
            a.s("name", Some(&c.name)).s("description", c.description.as_deref());
            let _ = writeln!(x, "    <Category{}/>", a.0);
        }
        let _ = writeln!(x, "  </LogCategories>");
    }
    if let Some(e) = &md.default_experiment {
        let mut a = attrs();
        a.real("startTime", e.start_time)
            .real("stopTime", e.stop_time)
            .real("tolerance", e.tolerance)
            .real("stepSize", e.step_size);
        let _ = writeln!(x, "  <DefaultExperiment{}/>", a.0);
    }
    // FMI 2 refers to variables by 1-based index.
    let index: std::collections::HashMap<u32, usize> =
        md.variables.iter().enumerate().map(|(i, var)| (var.value_reference, i + 1)).collect();
    let refer = |vr: u32| match v {
        FmiVersion::Fmi2 => index.get(&vr).copied().unwrap_or(0).to_string(),
        FmiVersion::Fmi3 => vr.to_string(),
    };
    let _ = writeln!(x, "  <ModelVariables>");
    for (i, var) in md.variables.iter().enumerate() {
        match v {
            FmiVersion::Fmi2 => variable2(&mut x, i + 1, var, &refer),
            FmiVersion::Fmi3 => variable3(&mut x, var),
        }
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let ms = &md.model_structure;
    let _ = writeln!(x, "  <ModelStructure>");
    let sections: [(&[Unknown], &str, &str); 5] = [
        (&ms.outputs, "Outputs", "Output"),
        (&ms.derivatives, "Derivatives", "ContinuousStateDerivative"),
        (&ms.clocked_states, "", "ClockedState"),
        (&ms.initial_unknowns, "InitialUnknowns", "InitialUnknown"),
        (&ms.event_indicators, "", "EventIndicator"),
    ];
    for (list, section2, element3) in sections {
        if list.is_empty() || (v == FmiVersion::Fmi2 && section2.is_empty()) {
            continue;
        }
        if v == FmiVersion::Fmi2 {
            let _ = writeln!(x, "    <{section2}>");
        }
        for u in list {
            let mut a = attrs();
            a.raw(if v == FmiVersion::Fmi2 { "index" } else { "valueReference" }, Some(refer(u.value_reference)))
                .raw(
                    "dependencies",
                    u.dependencies.as_ref().map(|d| d.iter().map(|&r| refer(r)).collect::<Vec<_>>().join(" ")),
                )
                .s("dependenciesKind", u.dependencies_kind.as_ref().map(|k| k.join(" ")).as_deref());
            match v {
                FmiVersion::Fmi2 => {
                    let _ = writeln!(x, "      <Unknown{}/>", a.0);
                }
                FmiVersion::Fmi3 => {
                    let _ = writeln!(x, "    <{element3}{}/>", a.0);
                }
            }
        }
        if v == FmiVersion::Fmi2 {
            let _ = writeln!(x, "    </{section2}>");
        }
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

fn interface(x: &mut String, v: FmiVersion, i: &Interface) {
    let (state, ser, dd) = match v {
        FmiVersion::Fmi2 => ("canGetAndSetFMUstate", "canSerializeFMUstate", "providesDirectionalDerivative"),
        FmiVersion::Fmi3 => ("canGetAndSetFMUState", "canSerializeFMUState", "providesDirectionalDerivatives"),
    };
    let mut a = attrs();
    a.s("modelIdentifier", Some(&i.model_identifier))
        .flag("canHandleVariableCommunicationStepSize", i.can_handle_variable_communication_step_size)
        .real("fixedInternalStepSize", i.fixed_internal_step_size)
        .raw("maxOutputDerivativeOrder", i.max_output_derivative_order.map(|n| n.to_string()))
        .raw(
            "recommendedIntermediateInputSmoothness",
            i.recommended_intermediate_input_smoothness.map(|n| n.to_string()),
        )
        .flag("needsExecutionTool", i.needs_execution_tool)
        .flag("completedIntegratorStepNotNeeded", i.completed_integrator_step_not_needed)
        .flag("needsCompletedIntegratorStep", i.needs_completed_integrator_step)
        .flag("canBeInstantiatedOnlyOncePerProcess", i.can_be_instantiated_only_once_per_process)
        .flag("canNotUseMemoryManagementFunctions", i.can_not_use_memory_management_functions)
        .flag(state, i.can_get_and_set_fmu_state)
        .flag(ser, i.can_serialize_fmu_state)
        .flag(dd, i.provides_directional_derivatives)
        .flag("providesAdjointDerivatives", i.provides_adjoint_derivatives)
        .flag("providesPerElementDependencies", i.provides_per_element_dependencies)
        .flag("canInterpolateInputs", i.can_interpolate_inputs)
        .flag("canRunAsynchronuously", i.can_run_asynchronuously)
        .flag("providesIntermediateUpdate", i.provides_intermediate_update)
        .flag("mightReturnEarlyFromDoStep", i.might_return_early_from_do_step)
        .flag("canReturnEarlyAfterIntermediateUpdate", i.can_return_early_after_intermediate_update)
        .raw("hasEventMode", i.has_event_mode.map(|b| b.to_string()))
        .flag("providesEvaluateDiscreteStates", i.provides_evaluate_discrete_states);
    let _ = writeln!(x, "  <{}{}/>", i.kind.element(), a.0);
}

fn unit(x: &mut String, u: &Unit) {
    let name = xml_escape(&u.name);
    if u.base_unit.is_none() && u.display_units.is_empty() {
        let _ = writeln!(x, r#"    <Unit name="{name}"/>"#);
        return;
    }
    let mut inner = String::new();
    if let Some(b) = &u.base_unit {
        let mut parts: Vec<String> = BASE_UNIT_NAMES
            .iter()
            .zip(b.exponents)
            .filter(|(_, e)| *e != 0)
            .map(|(n, e)| format!(r#"{n}="{e}""#))
            .collect();
        parts.extend(b.factor.map(|f| format!(r#"factor="{}""#, real_text(f))));
        parts.extend(b.offset.map(|f| format!(r#"offset="{}""#, real_text(f))));
        let _ = write!(inner, "<BaseUnit {}/>", parts.join(" "));
    }
    if u.display_units.is_empty() {
        let _ = writeln!(x, r#"    <Unit name="{name}">{inner}</Unit>"#);
        return;
    }
    let _ = writeln!(x, r#"    <Unit name="{name}">"#);
    if !inner.is_empty() {
        let _ = writeln!(x, "      {inner}");
    }
    for d in &u.display_units {
        let mut a = attrs();
        a.s("name", Some(&d.name)).real("factor", d.factor).real("offset", d.offset).flag("inverse", d.inverse);
        let _ = writeln!(x, "      <DisplayUnit{}/>", a.0);
    }
    let _ = writeln!(x, "    </Unit>");
}

fn type_attrs(a: &mut Attrs, t: &TypeAttrs) {
    a.s("quantity", t.quantity.as_deref())
        .s("unit", t.unit.as_deref())
        .s("displayUnit", t.display_unit.as_deref())
        .flag("relativeQuantity", t.relative_quantity)
        .flag("unbounded", t.unbounded)
        .value("min", &t.min)
        .value("max", &t.max)
        .value("nominal", &t.nominal);
}

fn items(x: &mut String, indent: &str, items: &[EnumItem]) {
    for it in items {
        let mut a = attrs();
        a.s("name", Some(&it.name))
            .raw("value", Some(it.value.to_string()))
            .s("description", it.description.as_deref());
        let _ = writeln!(x, "{indent}<Item{}/>", a.0);
    }
}

fn type_def(x: &mut String, v: FmiVersion, t: &TypeDef) {
    let mut a = attrs();
    type_attrs(&mut a, &t.attrs);
    let head = {
        let mut h = attrs();
        h.s("name", Some(&t.name)).s("description", t.description.as_deref());
        h.0
    };
    match v {
        FmiVersion::Fmi2 => {
            let el = t.ty.element(v).unwrap_or("Real");
            let _ = writeln!(x, "    <SimpleType{head}>");
            if t.items.is_empty() {
                let _ = writeln!(x, "      <{el}{}/>", a.0);
            } else {
                let _ = writeln!(x, "      <{el}{}>", a.0);
                items(x, "        ", &t.items);
                let _ = writeln!(x, "      </{el}>");
            }
            let _ = writeln!(x, "    </SimpleType>");
        }
        FmiVersion::Fmi3 => {
            let el = format!("{}Type", t.ty.name());
            if t.items.is_empty() {
                let _ = writeln!(x, "    <{el}{head}{}/>", a.0);
            } else {
                let _ = writeln!(x, "    <{el}{head}{}>", a.0);
                items(x, "      ", &t.items);
                let _ = writeln!(x, "    </{el}>");
            }
        }
    }
}

fn common(a: &mut Attrs, var: &Variable) {
    a.s("name", Some(&var.name))
        .raw("valueReference", Some(var.value_reference.to_string()))
        .s("causality", Some(var.causality.text()))
        .s("variability", var.variability_attr.map(Variability::text))
        .s("initial", var.initial.map(Initial::text))
        .s("description", var.description.as_deref())
        .raw("canHandleMultipleSetPerTimeInstant", var.can_handle_multiple_set_per_time_instant.map(|b| b.to_string()));
}

fn variable2(x: &mut String, index: usize, var: &Variable, refer: &dyn Fn(u32) -> String) {
    let mut a = attrs();
    common(&mut a, var);
    let mut t = attrs();
    t.s("declaredType", var.declared_type.as_deref());
    type_attrs(&mut t, &var.attrs);
    t.raw("start", var.start.first().map(|s| xml_escape(&value_text(s)))).raw("derivative", var.derivative.map(refer));
    let el = var.ty.element(FmiVersion::Fmi2).unwrap_or("Real");
    let _ = writeln!(x, "    <!-- index {index} -->");
    let _ = writeln!(x, "    <ScalarVariable{}>", a.0);
    let _ = writeln!(x, "      <{el}{}/>", t.0);
    let _ = writeln!(x, "    </ScalarVariable>");
}

fn variable3(x: &mut String, var: &Variable) {
    let mut a = attrs();
    common(&mut a, var);
    if !var.clocks.is_empty() {
        a.raw("clocks", Some(var.clocks.iter().map(u32::to_string).collect::<Vec<_>>().join(" ")));
    }
    a.s("declaredType", var.declared_type.as_deref());
    type_attrs(&mut a, &var.attrs);
    let element_starts = matches!(var.ty, VarType::String | VarType::Binary);
    if !element_starts && !var.start.is_empty() {
        a.raw("start", Some(var.start.iter().map(|s| xml_escape(&value_text(s))).collect::<Vec<_>>().join(" ")));
    }
    a.raw("derivative", var.derivative.map(|d| d.to_string()));
    if let Some(c) = &var.clock {
        a.flag("canBeDeactivated", c.can_be_deactivated)
            .raw("priority", c.priority.map(|p| p.to_string()))
            .s("intervalVariability", c.interval_variability.as_deref())
            .real("intervalDecimal", c.interval_decimal)
            .real("shiftDecimal", c.shift_decimal)
            .flag("supportsFraction", c.supports_fraction)
            .raw("resolution", c.resolution.map(|p| p.to_string()))
            .raw("intervalCounter", c.interval_counter.map(|p| p.to_string()))
            .raw("shiftCounter", c.shift_counter.map(|p| p.to_string()));
    }
    let el = var.ty.name();
    let mut children = String::new();
    for d in &var.dimensions {
        let _ = match d {
            Dimension::Fixed(n) => writeln!(children, r#"      <Dimension start="{n}"/>"#),
            Dimension::Parameter(vr) => writeln!(children, r#"      <Dimension valueReference="{vr}"/>"#),
        };
    }
    if element_starts {
        for s in &var.start {
            let _ = writeln!(children, r#"      <Start value="{}"/>"#, xml_escape(&value_text(s)));
        }
    }
    if children.is_empty() {
        let _ = writeln!(x, "    <{el}{}/>", a.0);
    } else {
        let _ = writeln!(x, "    <{el}{}>", a.0);
        x.push_str(&children);
        let _ = writeln!(x, "    </{el}>");
    }
}
