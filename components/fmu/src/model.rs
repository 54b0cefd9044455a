//! The importer's view of a model description: [`ModelDesc`], made by [`from_schema`] from
//! the one reader's [`torsion_fmi_schema::ModelDescription`] (this crate parses no XML).
//!
//! Kept: the version, model name, GUID / instantiation token, the `<CoSimulation>`
//! capabilities, `DefaultExperiment`, the variables of the supported types (with
//! `declaredType` units and ranges from `TypeDefinitions`), and the output dependencies of
//! `ModelStructure`. An FMI 3 array becomes one [`ModelVar`] per element, named 1-based as in
//! Modelica and SSP (`x[1]`, `x[2]`; `A[1,1]`, `A[1,2]`, … row-major), its extents from
//! `<Dimension start>` or from the start value of the structural parameter a
//! `<Dimension valueReference>` names; arrays of more than [`MAX_ARRAY_ELEMENTS`] elements are
//! refused. Variables of other types (String, Binary, Clock) are kept aside in
//! [`ModelDesc::unsupported`] with the reason.
#![forbid(unsafe_code)]

use std::collections::HashMap;
pub use torsion_fmi_schema::FmiVersion;
use torsion_fmi_schema::{self as schema, InterfaceKind, VarType};
pub use torsion_fmi_schema::{Causality as FmiCausality, Variability as FmiVariability};

/// The C type a variable is exchanged with. FMI 2: `Real` = F64, `Integer` and
/// `Enumeration` = I32, `Boolean` = Bool (`int`); FMI 3: the type of the element
/// (`Enumeration` = I64, `Boolean` = Bool (`bool`)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ValueKind {
    /// `double`: FMI 2 `Real`, FMI 3 `Float64`.
    F64,
    /// `float`: FMI 3 `Float32`.
    F32,
    /// `int8_t`: FMI 3 `Int8`.
    I8,
    /// `uint8_t`: FMI 3 `UInt8`.
    U8,
    /// `int16_t`: FMI 3 `Int16`.
    I16,
    /// `uint16_t`: FMI 3 `UInt16`.
    U16,
    /// `int32_t`: FMI 2 `Integer` and `Enumeration`, FMI 3 `Int32`.
    I32,
    /// `uint32_t`: FMI 3 `UInt32`.
    U32,
    /// `int64_t`: FMI 3 `Int64` and `Enumeration`.
    I64,
    /// `uint64_t`: FMI 3 `UInt64`.
    U64,
    /// `Boolean`: FMI 2 `int`, FMI 3 `bool`.
    Bool,
}

impl ValueKind {
    /// Whether values are whole numbers (torsion type Integer).
    pub fn is_integer(self) -> bool {
        !matches!(self, ValueKind::F64 | ValueKind::F32 | ValueKind::Bool)
    }
    /// `[min, max]` of the C type (integers), `None` for reals and booleans.
    pub fn int_range(self) -> Option<(f64, f64)> {
        Some(match self {
            ValueKind::I8 => (i8::MIN as f64, i8::MAX as f64),
            ValueKind::U8 => (0.0, u8::MAX as f64),
            ValueKind::I16 => (i16::MIN as f64, i16::MAX as f64),
            ValueKind::U16 => (0.0, u16::MAX as f64),
            ValueKind::I32 => (i32::MIN as f64, i32::MAX as f64),
            ValueKind::U32 => (0.0, u32::MAX as f64),
            ValueKind::I64 => (i64::MIN as f64, i64::MAX as f64),
            ValueKind::U64 => (0.0, u64::MAX as f64),
            _ => return None,
        })
    }
}

pub use torsion_fmi_schema::arrays::MAX_ARRAY_ELEMENTS;

/// Where an element of an FMI 3 array variable is in the array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Element {
    /// Row-major index of the element, 0-based.
    pub index: u32,
    /// Number of elements of the array.
    pub count: u32,
}

/// One scalar variable of a supported type, or one element of an FMI 3 array.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelVar {
    /// `name`.
    pub name: String,
    /// `valueReference`.
    pub vr: u32,
    /// The C type it is exchanged with.
    pub kind: ValueKind,
    /// `causality`.
    pub causality: FmiCausality,
    /// `variability` (or the default of its type).
    pub variability: FmiVariability,
    /// `initial` attribute, if given.
    pub initial: Option<schema::Initial>,
    /// `start` (booleans as 0 / 1; an array: this element's).
    pub start: Option<f64>,
    /// The `start` value as written, exact (an Int64 / UInt64 beyond ±2^53 differs from `start`).
    pub start_value: Option<schema::Value>,
    /// The array element this is (`None`: a scalar variable).
    pub element: Option<Element>,
    /// `min` as written (or its `declaredType`'s), exact.
    pub min_value: Option<schema::Value>,
    /// `max` as written (or its `declaredType`'s), exact.
    pub max_value: Option<schema::Value>,
    /// `min`, else that of its `declaredType`.
    pub min: Option<f64>,
    /// `max`, else that of its `declaredType`.
    pub max: Option<f64>,
    /// `unit`, else that of its `declaredType`, else empty.
    pub unit: String,
    /// `description` (empty if absent).
    pub description: String,
}

/// The `<CoSimulation>` element.
#[derive(Debug, Clone, PartialEq)]
pub struct CoSim {
    /// `modelIdentifier`: the binary's file stem (checked to be a plain file name).
    pub model_identifier: String,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_step: bool,
    /// FMI 3 `fixedInternalStepSize`.
    pub fixed_internal_step: Option<f64>,
    /// `canGetAndSetFMUstate` (FMI 2) / `canGetAndSetFMUState` (FMI 3).
    pub can_get_and_set_state: bool,
    /// `canSerializeFMUstate` (FMI 2) / `canSerializeFMUState` (FMI 3).
    pub can_serialize_state: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub only_once_per_process: bool,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
}

/// The `<ModelExchange>` element and the continuous states (FMI 2.0.4 §3.2, FMI 3.0.2 §3.1).
#[derive(Debug, Clone, PartialEq)]
pub struct MeDesc {
    /// `modelIdentifier` of `<ModelExchange>`.
    pub model_identifier: String,
    /// `canGetAndSetFMUstate` of `<ModelExchange>`.
    pub can_get_and_set_state: bool,
    /// `canSerializeFMUstate` of `<ModelExchange>`.
    pub can_serialize_state: bool,
    /// `canBeInstantiatedOnlyOncePerProcess` of `<ModelExchange>`.
    pub only_once_per_process: bool,
    /// `needsExecutionTool` of `<ModelExchange>`.
    pub needs_execution_tool: bool,
    /// FMI 2: not `completedIntegratorStepNotNeeded`; FMI 3: `needsCompletedIntegratorStep`.
    pub needs_completed_integrator_step: bool,
    /// Value reference of each continuous state, in the order of the derivatives in `ModelStructure`.
    pub states: Vec<u32>,
    /// `nominal` of each state (1 where none is given).
    pub nominals: Vec<f64>,
    /// FMI 2 `numberOfEventIndicators`, FMI 3 the `EventIndicator`s of `ModelStructure`.
    pub event_indicators: usize,
}

/// The parts of `modelDescription.xml` the importer uses.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDesc {
    /// `fmiVersion`.
    pub version: FmiVersion,
    /// `modelName` (empty if absent).
    pub model_name: String,
    /// `description` (empty if absent).
    pub description: String,
    /// FMI 2 `guid`, FMI 3 `instantiationToken`.
    pub token: String,
    /// The `<CoSimulation>` element.
    pub cs: CoSim,
    /// `DefaultExperiment` `startTime`.
    pub start_time: Option<f64>,
    /// `DefaultExperiment` `stopTime`.
    pub stop_time: Option<f64>,
    /// `DefaultExperiment` `stepSize`.
    pub step_size: Option<f64>,
    /// Supported scalar variables in document order.
    pub vars: Vec<ModelVar>,
    /// Variables of unsupported types: (name, causality text, why).
    pub unsupported: Vec<(String, String, String)>,
    /// Output dependencies by output value reference: `None` = the
    /// `dependencies` attribute is absent (depends on all knowns); outputs not
    /// listed in `ModelStructure` are absent from the map.
    pub output_deps: HashMap<u32, Option<Vec<u32>>>,
    /// The FMU has a `<CoSimulation>` element.
    pub has_cs: bool,
    /// The `<ModelExchange>` element, if the FMU has one.
    pub me: Option<MeDesc>,
}

/// Why [`parse`] or [`from_schema`] failed.
#[derive(Debug, Clone, PartialEq)]
pub enum ParseError {
    /// The reader refused the document (bound, XML, value, reference): where and what.
    Read(Box<schema::ReadError>),
    /// Well-formed but not a usable model description: what is wrong.
    Description(String),
    /// No `<CoSimulation>`, only `<ModelExchange>`: the `modelName`.
    ModelExchangeOnly(String),
}

/// Read `modelDescription.xml` with [`torsion_fmi_schema::read`] and take the importer's view.
pub fn parse(xml: &str) -> Result<ModelDesc, ParseError> {
    from_schema(&schema::read(xml).map_err(|e| ParseError::Read(Box::new(e)))?)
}

/// The C type of a scalar of type `t` in FMI `v`, `None` for the types the importer does not exchange.
fn value_kind(v: FmiVersion, t: VarType) -> Option<ValueKind> {
    Some(match t {
        VarType::Float64 => ValueKind::F64,
        VarType::Float32 => ValueKind::F32,
        VarType::Int8 => ValueKind::I8,
        VarType::UInt8 => ValueKind::U8,
        VarType::Int16 => ValueKind::I16,
        VarType::UInt16 => ValueKind::U16,
        VarType::Int32 => ValueKind::I32,
        VarType::UInt32 => ValueKind::U32,
        VarType::Int64 => ValueKind::I64,
        VarType::UInt64 => ValueKind::U64,
        VarType::Boolean => ValueKind::Bool,
        VarType::Enumeration if v == FmiVersion::Fmi2 => ValueKind::I32,
        VarType::Enumeration => ValueKind::I64,
        VarType::String | VarType::Binary | VarType::Clock => return None,
    })
}

fn num(v: &Option<schema::Value>) -> Option<f64> {
    v.as_ref().and_then(schema::Value::as_f64)
}

/// The importer's view of a model description for Co-Simulation (see the module doc).
pub fn from_schema(md: &schema::ModelDescription) -> Result<ModelDesc, ParseError> {
    from_schema_as(md, InterfaceKind::CoSimulation)
}

/// The `<ModelExchange>` element and the continuous states of `md`, if it has the element.
fn me_desc(md: &schema::ModelDescription) -> Result<Option<MeDesc>, ParseError> {
    let Some(mei) = md.interface(InterfaceKind::ModelExchange) else { return Ok(None) };
    let by_vr: HashMap<u32, &schema::Variable> = md.variables.iter().map(|v| (v.value_reference, v)).collect();
    let (mut states, mut nominals) = (Vec::new(), Vec::new());
    for d in &md.model_structure.derivatives {
        let Some(x) = by_vr.get(&d.value_reference).and_then(|v| v.derivative) else {
            return Err(ParseError::Description(format!(
                "the derivative with value reference {} in <ModelStructure> has no 'derivative' attribute naming its state",
                d.value_reference
            )));
        };
        let nominal = by_vr.get(&x).and_then(|v| {
            num(&v.attrs.nominal).or_else(|| {
                let t = v.declared_type.as_deref()?;
                md.types.iter().find(|d| d.name == t).and_then(|d| num(&d.attrs.nominal))
            })
        });
        states.push(x);
        nominals.push(nominal.filter(|n| n.is_finite() && *n > 0.0).unwrap_or(1.0));
    }
    let event_indicators = match md.fmi_version {
        FmiVersion::Fmi2 => md.number_of_event_indicators.unwrap_or(0) as usize,
        FmiVersion::Fmi3 => md.model_structure.event_indicators.len(),
    };
    Ok(Some(MeDesc {
        model_identifier: mei.model_identifier.clone(),
        can_get_and_set_state: mei.can_get_and_set_fmu_state,
        can_serialize_state: mei.can_serialize_fmu_state,
        only_once_per_process: mei.can_be_instantiated_only_once_per_process,
        needs_execution_tool: mei.needs_execution_tool,
        needs_completed_integrator_step: match md.fmi_version {
            FmiVersion::Fmi2 => !mei.completed_integrator_step_not_needed,
            FmiVersion::Fmi3 => mei.needs_completed_integrator_step,
        },
        states,
        nominals,
        event_indicators,
    }))
}

/// The importer's view of a model description for the interface `kind` (Co-Simulation or
/// Model Exchange, see the module doc).
pub fn from_schema_as(md: &schema::ModelDescription, kind: InterfaceKind) -> Result<ModelDesc, ParseError> {
    let version = md.fmi_version;
    let me = me_desc(md)?;
    let has_cs = md.co_simulation().is_some();
    let chosen = if kind == InterfaceKind::ModelExchange { md.interface(kind) } else { md.co_simulation() };
    let Some(csi) = chosen else {
        if kind == InterfaceKind::ModelExchange {
            return Err(ParseError::Description(
                "Model Exchange was asked for (interface \"model-exchange\"), but there is no <ModelExchange> element \
                 (the FMU offers co-simulation only)"
                    .into(),
            ));
        }
        if me.is_some() {
            return Err(ParseError::ModelExchangeOnly(md.model_name.clone()));
        }
        if md.interface(InterfaceKind::ScheduledExecution).is_some() {
            return Err(ParseError::Description(
                "it offers only Scheduled Execution (<ScheduledExecution>: model partitions started by \
                 clocks, FMI 3.0 §5), which torsion does not import; torsion imports Co-Simulation \
                 (<CoSimulation>)"
                    .into(),
            ));
        }
        return Err(ParseError::Description("there is no <CoSimulation> element (nor <ModelExchange>)".into()));
    };
    let cs = CoSim {
        model_identifier: csi.model_identifier.clone(),
        can_handle_variable_step: csi.can_handle_variable_communication_step_size
            || kind == InterfaceKind::ModelExchange,
        fixed_internal_step: csi.fixed_internal_step_size,
        can_get_and_set_state: csi.can_get_and_set_fmu_state,
        can_serialize_state: csi.can_serialize_fmu_state,
        only_once_per_process: csi.can_be_instantiated_only_once_per_process,
        needs_execution_tool: csi.needs_execution_tool,
    };
    let types: HashMap<&str, &schema::TypeDef> = md.types.iter().map(|t| (t.name.as_str(), t)).collect();
    let by_vr = schema::arrays::by_value_reference(&md.variables);
    let mut vars = Vec::new();
    let mut unsupported = Vec::new();
    for v in &md.variables {
        let shape = schema::arrays::shape(v, &by_vr);
        let why = match (value_kind(version, v.ty), shape.as_ref().err()) {
            (None, _) => Some(match version {
                FmiVersion::Fmi2 => {
                    format!("type {} is not supported (Real, Integer, Enumeration and Boolean are)", v.ty.element(version).unwrap_or("?"))
                }
                FmiVersion::Fmi3 => format!(
                    "type {} is not supported (Float64, Float32, Int8..Int64, UInt8..UInt64, Enumeration and Boolean are)",
                    v.ty.name()
                ),
            }),
            (Some(_), Some(why)) => Some(why.clone()),
            (Some(_), None) => None,
        };
        let Some(kind) = value_kind(version, v.ty).filter(|_| why.is_none()) else {
            unsupported.push((v.name.clone(), v.causality.text().to_string(), why.unwrap_or_default()));
            continue;
        };
        let td = v.declared_type.as_deref().and_then(|t| types.get(t)).map(|t| &t.attrs);
        let (ext, n) = shape.unwrap_or_else(|_| (Vec::new(), 1));
        let min_value = v.attrs.min.clone().or_else(|| td.and_then(|t| t.min.clone()));
        let max_value = v.attrs.max.clone().or_else(|| td.and_then(|t| t.max.clone()));
        for k in 0..n {
            let start_value = v.start.get(k as usize).or(v.start.first()).cloned();
            vars.push(ModelVar {
                name: if v.is_array() { schema::arrays::element_name(&v.name, &ext, k) } else { v.name.clone() },
                vr: v.value_reference,
                kind,
                causality: v.causality,
                variability: v.variability(),
                initial: v.initial,
                start: start_value.as_ref().and_then(schema::Value::as_f64),
                start_value,
                element: v.is_array().then_some(Element { index: k as u32, count: n as u32 }),
                min: num(&min_value),
                max: num(&max_value),
                min_value: min_value.clone(),
                max_value: max_value.clone(),
                unit: v.attrs.unit.clone().or_else(|| td.and_then(|t| t.unit.clone())).unwrap_or_default(),
                description: v.description.clone().unwrap_or_default(),
            });
        }
    }
    let output_deps = md.model_structure.outputs.iter().map(|u| (u.value_reference, u.dependencies.clone())).collect();
    let de = md.default_experiment.unwrap_or_default();
    Ok(ModelDesc {
        version,
        model_name: md.model_name.clone(),
        description: md.description.clone().unwrap_or_default(),
        token: md.token.clone(),
        cs,
        start_time: de.start_time,
        stop_time: de.stop_time,
        step_size: de.step_size,
        vars,
        unsupported,
        output_deps,
        has_cs,
        me,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const FMI2: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
  <CoSimulation modelIdentifier="m" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true"/>
  <TypeDefinitions><SimpleType name="Torque"><Real unit="N.m" min="-5" max="5"/></SimpleType></TypeDefinitions>
  <DefaultExperiment startTime="0" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="9" causality="independent"><Real/></ScalarVariable>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed" initial="exact"><Real start="2" min="0"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input"><Real start="0" declaredType="Torque"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="z" valueReference="3" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="label" valueReference="4" causality="parameter" variability="fixed"><String start="a"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="5" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="6" causality="local"><Boolean/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="4" dependencies="3"/><Unknown index="5" dependencies=""/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn fmi2_variables_types_declared_types_and_dependencies_are_read() {
        let m = parse(FMI2).unwrap();
        assert_eq!(m.version, FmiVersion::Fmi2);
        assert_eq!(m.token, "{g}");
        assert!(m.cs.can_handle_variable_step && m.cs.can_get_and_set_state && !m.cs.can_serialize_state);
        assert_eq!(m.step_size, Some(0.001));
        let names: Vec<_> = m.vars.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["time", "k", "u", "y", "z", "n", "on"]);
        let u = &m.vars[2];
        assert_eq!(
            (u.unit.as_str(), u.min, u.max, u.variability),
            ("N.m", Some(-5.0), Some(5.0), FmiVariability::Continuous)
        );
        assert_eq!(m.vars[5].kind, ValueKind::I32);
        assert_eq!(m.vars[6].variability, FmiVariability::Discrete);
        assert_eq!(m.unsupported[0].0, "label");
        assert!(m.unsupported[0].2.contains("String"));
        assert_eq!(m.output_deps[&2], Some(vec![1]));
        assert_eq!(m.output_deps[&3], Some(vec![]));
    }

    #[test]
    fn fmi3_elements_arrays_and_value_reference_dependencies_are_read() {
        let xml = r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t">
  <CoSimulation modelIdentifier="m" fixedInternalStepSize="1e-3" canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <ModelVariables>
    <Float64 name="u" valueReference="10" causality="input" start="1"/>
    <Float32 name="y" valueReference="11" causality="output"/>
    <UInt16 name="c" valueReference="12" causality="output"/>
    <Float64 name="a" valueReference="13" causality="output"><Dimension start="2"/></Float64>
    <Binary name="b" valueReference="14" causality="input"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="11" dependencies="10"/><Output valueReference="12"/></ModelStructure>
</fmiModelDescription>"#;
        let m = parse(xml).unwrap();
        assert_eq!(m.version, FmiVersion::Fmi3);
        assert_eq!(m.cs.fixed_internal_step, Some(1e-3));
        assert!(!m.cs.can_handle_variable_step && m.cs.can_serialize_state);
        use ValueKind::{F32, F64, U16};
        assert_eq!(m.vars.iter().map(|v| v.kind).collect::<Vec<_>>(), [F64, F32, U16, F64, F64]);
        assert_eq!(m.vars[2].variability, FmiVariability::Discrete);
        // the array `a` is its elements a[1], a[2]: one value reference, element index and count
        let a: Vec<_> = m.vars[3..].iter().map(|v| (v.name.as_str(), v.vr, v.element)).collect();
        let e = |index| Some(Element { index, count: 2 });
        assert_eq!(a, [("a[1]", 13, e(0)), ("a[2]", 13, e(1))]);
        assert_eq!(m.unsupported.len(), 1);
        assert!(m.unsupported[0].2.contains("Binary"));
        assert_eq!(m.output_deps[&11], Some(vec![10]));
        assert_eq!(m.output_deps[&12], None);
    }

    #[test]
    fn versions_model_exchange_and_bad_attributes_are_refused_with_reasons() {
        let v1 = r#"<fmiModelDescription fmiVersion="1.0" modelName="m" guid="g"/>"#;
        assert!(
            matches!(parse(v1), Err(ParseError::Read(e)) if matches!(e.kind, schema::ReadErrorKind::Version { .. }))
        );
        let me = r#"<fmiModelDescription fmiVersion="2.0" modelName="me" guid="g"><ModelExchange modelIdentifier="me"/><ModelVariables/></fmiModelDescription>"#;
        assert_eq!(parse(me), Err(ParseError::ModelExchangeOnly("me".into())));
        let bad = FMI2.replace(r#"valueReference="5""#, r#"valueReference="five""#);
        match parse(&bad) {
            Err(ParseError::Read(e)) => assert!(e.to_string().contains("'n'") && e.to_string().contains("five"), "{e}"),
            other => panic!("{other:?}"),
        }
        assert!(
            matches!(parse("<fmiModelDescription"), Err(ParseError::Read(e)) if matches!(e.kind, schema::ReadErrorKind::Xml { .. }))
        );
        let path = FMI2.replace(r#"modelIdentifier="m""#, r#"modelIdentifier="../m""#);
        assert!(matches!(parse(&path), Err(ParseError::Read(e)) if e.to_string().contains("a file name")));
    }
}
