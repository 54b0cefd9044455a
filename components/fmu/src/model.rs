//! `modelDescription.xml` of FMI 2.0 and FMI 3.0 → [`ModelDesc`] (parsed with roxmltree).
//!
//! Only what the importer uses is read: the version, model name, GUID /
//! instantiation token, the `<CoSimulation>` capabilities, `DefaultExperiment`,
//! the scalar variables of the supported types (with `declaredType` units and
//! ranges from `TypeDefinitions`), and the output dependencies of
//! `ModelStructure`. Variables of other types (String, Binary, Clock, FMI 3
//! arrays) are kept aside in [`ModelDesc::unsupported`] with the reason.
#![forbid(unsafe_code)]

use roxmltree::{Document, Node};
use std::collections::HashMap;

/// FMI major version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FmiVersion {
    /// FMI 2.0 (`fmiVersion="2.x"`).
    V2,
    /// FMI 3.0 (`fmiVersion="3.x"`).
    V3,
}

impl FmiVersion {
    /// `"2.0"` or `"3.0"`.
    pub fn text(self) -> &'static str {
        match self {
            FmiVersion::V2 => "2.0",
            FmiVersion::V3 => "3.0",
        }
    }
}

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

/// FMI causality (both versions).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiCausality {
    /// `parameter`.
    Parameter,
    /// `calculatedParameter`.
    CalculatedParameter,
    /// `structuralParameter` (FMI 3).
    StructuralParameter,
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `local` (also when `causality` is absent).
    Local,
    /// `independent` (the time).
    Independent,
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVariability {
    /// `constant`.
    Constant,
    /// `fixed`.
    Fixed,
    /// `tunable`.
    Tunable,
    /// `discrete` (the default of integer and boolean variables).
    Discrete,
    /// `continuous` (the default of real variables).
    Continuous,
}

/// One scalar variable of a supported type.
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
    pub initial: Option<String>,
    /// `start` (booleans as 0 / 1).
    pub start: Option<f64>,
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
}

type R<T> = Result<T, String>;

fn attr_bool(n: Node, name: &str) -> R<bool> {
    match n.attribute(name) {
        None => Ok(false),
        Some("true") | Some("1") => Ok(true),
        Some("false") | Some("0") => Ok(false),
        Some(x) => Err(format!("<{}> {name}=\"{x}\" is not a boolean (true or false)", n.tag_name().name())),
    }
}

fn attr_f64(n: Node, name: &str) -> R<Option<f64>> {
    match n.attribute(name) {
        None => Ok(None),
        Some(x) => parse_f64(x.trim())
            .map(Some)
            .ok_or_else(|| format!("<{}> {name}=\"{x}\" is not a number", n.tag_name().name())),
    }
}

fn parse_f64(x: &str) -> Option<f64> {
    match x {
        "INF" | "inf" | "+INF" => Some(f64::INFINITY),
        "-INF" | "-inf" => Some(f64::NEG_INFINITY),
        "true" => Some(1.0),
        "false" => Some(0.0),
        _ => x.parse::<f64>().ok(),
    }
}

fn child<'a, 'i>(n: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    n.children().find(|c| c.is_element() && c.tag_name().name() == tag)
}

fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

fn causality(text: &str) -> R<FmiCausality> {
    Ok(match text {
        "parameter" => FmiCausality::Parameter,
        "calculatedParameter" => FmiCausality::CalculatedParameter,
        "structuralParameter" => FmiCausality::StructuralParameter,
        "input" => FmiCausality::Input,
        "output" => FmiCausality::Output,
        "local" => FmiCausality::Local,
        "independent" => FmiCausality::Independent,
        x => return Err(format!("causality=\"{x}\" is not an FMI causality")),
    })
}

fn variability(text: &str) -> R<FmiVariability> {
    Ok(match text {
        "constant" => FmiVariability::Constant,
        "fixed" => FmiVariability::Fixed,
        "tunable" => FmiVariability::Tunable,
        "discrete" => FmiVariability::Discrete,
        "continuous" => FmiVariability::Continuous,
        x => return Err(format!("variability=\"{x}\" is not an FMI variability")),
    })
}

/// Unit, min and max of a `declaredType`.
#[derive(Default, Clone)]
struct TypeDef {
    unit: Option<String>,
    min: Option<f64>,
    max: Option<f64>,
}

fn type_defs(root: Node) -> R<HashMap<String, TypeDef>> {
    let mut m = HashMap::new();
    if let Some(td) = child(root, "TypeDefinitions") {
        for t in elements(td) {
            // FMI 2: <SimpleType name><Real unit min max/></SimpleType>; FMI 3: <Float64Type name unit min max/>.
            let body = if t.tag_name().name() == "SimpleType" { elements(t).next().unwrap_or(t) } else { t };
            if let Some(name) = t.attribute("name") {
                let d = TypeDef {
                    unit: body.attribute("unit").map(str::to_string),
                    min: attr_f64(body, "min")?,
                    max: attr_f64(body, "max")?,
                };
                m.insert(name.to_string(), d);
            }
        }
    }
    Ok(m)
}

/// Parse `modelDescription.xml`. `Err` is a sentence; [`crate::FmuError`] adds the file.
pub fn parse(xml: &str) -> Result<ModelDesc, ParseError> {
    let doc = Document::parse(xml).map_err(|e| ParseError::Xml(e.to_string()))?;
    let root = doc.root_element();
    let d = ParseError::Description;
    if root.tag_name().name() != "fmiModelDescription" {
        return Err(d(format!("the root element is <{}>, not <fmiModelDescription>", root.tag_name().name())));
    }
    let version_text =
        root.attribute("fmiVersion").ok_or_else(|| d("<fmiModelDescription> has no fmiVersion".into()))?;
    let version = if version_text.starts_with("2.") {
        FmiVersion::V2
    } else if version_text.starts_with("3.") {
        FmiVersion::V3
    } else {
        return Err(ParseError::Version(version_text.to_string()));
    };
    let model_name = root.attribute("modelName").unwrap_or("").to_string();
    let token_attr = match version {
        FmiVersion::V2 => "guid",
        FmiVersion::V3 => "instantiationToken",
    };
    let token =
        root.attribute(token_attr).ok_or_else(|| d(format!("<fmiModelDescription> has no {token_attr}")))?.to_string();
    let Some(csn) = child(root, "CoSimulation") else {
        if child(root, "ModelExchange").is_some() {
            return Err(ParseError::ModelExchangeOnly(model_name));
        }
        return Err(d("there is no <CoSimulation> element (nor <ModelExchange>)".into()));
    };
    let (state_attr, ser_attr) = match version {
        FmiVersion::V2 => ("canGetAndSetFMUstate", "canSerializeFMUstate"),
        FmiVersion::V3 => ("canGetAndSetFMUState", "canSerializeFMUState"),
    };
    let model_identifier =
        csn.attribute("modelIdentifier").ok_or_else(|| d("<CoSimulation> has no modelIdentifier".into()))?.to_string();
    if model_identifier.is_empty() || model_identifier.contains(['/', '\\', '\0']) || model_identifier.contains("..") {
        return Err(d(format!("<CoSimulation> modelIdentifier=\"{model_identifier}\" is not a file name")));
    }
    let cs = CoSim {
        model_identifier,
        can_handle_variable_step: attr_bool(csn, "canHandleVariableCommunicationStepSize").map_err(d)?,
        fixed_internal_step: attr_f64(csn, "fixedInternalStepSize").map_err(d)?,
        can_get_and_set_state: attr_bool(csn, state_attr).map_err(d)?,
        can_serialize_state: attr_bool(csn, ser_attr).map_err(d)?,
        only_once_per_process: attr_bool(csn, "canBeInstantiatedOnlyOncePerProcess").map_err(d)?,
        needs_execution_tool: attr_bool(csn, "needsExecutionTool").map_err(d)?,
    };
    let (start_time, stop_time, step_size) = match child(root, "DefaultExperiment") {
        Some(e) => (
            attr_f64(e, "startTime").map_err(d)?,
            attr_f64(e, "stopTime").map_err(d)?,
            attr_f64(e, "stepSize").map_err(d)?,
        ),
        None => (None, None, None),
    };
    let types = type_defs(root).map_err(d)?;
    let mv = child(root, "ModelVariables").ok_or_else(|| d("there is no <ModelVariables> element".into()))?;
    let mut vars = Vec::new();
    let mut unsupported = Vec::new();
    // FMI 2: 1-based index of each ScalarVariable → its value reference (for ModelStructure).
    let mut index_vr: Vec<u32> = Vec::new();
    for (pos, sv) in elements(mv).enumerate() {
        let parsed = match version {
            FmiVersion::V2 => scalar2(sv, &types),
            FmiVersion::V3 => scalar3(sv, &types),
        };
        let v = parsed.map_err(|e| {
            let name = sv.attribute("name").unwrap_or("?");
            d(format!("variable #{} '{name}': {e}", pos + 1))
        })?;
        match v {
            Scalar::Ok(v) => {
                index_vr.push(v.vr);
                vars.push(v);
            }
            Scalar::Unsupported { name, vr, causality, why } => {
                index_vr.push(vr);
                unsupported.push((name, causality, why));
            }
        }
    }
    let mut output_deps = HashMap::new();
    if let Some(ms) = child(root, "ModelStructure") {
        let outs: Vec<Node> = match version {
            FmiVersion::V2 => child(ms, "Outputs").map(|o| elements(o).collect()).unwrap_or_default(),
            FmiVersion::V3 => elements(ms).filter(|e| e.tag_name().name() == "Output").collect(),
        };
        for o in outs {
            let key = match version {
                FmiVersion::V2 => {
                    let i = int_attr(o, "index").map_err(d)?;
                    *index_vr.get((i as usize).wrapping_sub(1)).ok_or_else(|| {
                        d(format!("ModelStructure/Outputs: index=\"{i}\" is not in 1..={}", index_vr.len()))
                    })?
                }
                FmiVersion::V3 => int_attr(o, "valueReference").map_err(d)? as u32,
            };
            let deps = match o.attribute("dependencies") {
                None => None,
                Some(text) => {
                    let mut ds = Vec::new();
                    for w in text.split_whitespace() {
                        let i: u64 =
                            w.parse().map_err(|_| d(format!("ModelStructure: dependency '{w}' is not a number")))?;
                        ds.push(match version {
                            FmiVersion::V2 => *index_vr.get((i as usize).wrapping_sub(1)).ok_or_else(|| {
                                d(format!("ModelStructure: dependency index {i} is not in 1..={}", index_vr.len()))
                            })?,
                            FmiVersion::V3 => i as u32,
                        });
                    }
                    Some(ds)
                }
            };
            output_deps.insert(key, deps);
        }
    }
    Ok(ModelDesc {
        version,
        model_name,
        description: root.attribute("description").unwrap_or("").to_string(),
        token,
        cs,
        start_time,
        stop_time,
        step_size,
        vars,
        unsupported,
        output_deps,
    })
}

/// Why [`parse`] failed.
#[derive(Debug, Clone, PartialEq)]
pub enum ParseError {
    /// Not well-formed XML: the parser's message.
    Xml(String),
    /// Well-formed but not a usable model description: what is wrong.
    Description(String),
    /// `fmiVersion` is neither 2.x nor 3.x: its text.
    Version(String),
    /// No `<CoSimulation>`, only `<ModelExchange>`: the `modelName`.
    ModelExchangeOnly(String),
}

fn int_attr(n: Node, name: &str) -> R<u64> {
    let t = n.attribute(name).ok_or_else(|| format!("<{}> has no {name}", n.tag_name().name()))?;
    t.trim()
        .parse::<u64>()
        .map_err(|_| format!("<{}> {name}=\"{t}\" is not a non-negative integer", n.tag_name().name()))
}

enum Scalar {
    Ok(ModelVar),
    Unsupported { name: String, vr: u32, causality: String, why: String },
}

struct Common {
    name: String,
    vr: u32,
    causality: FmiCausality,
    causality_text: String,
    variability: Option<FmiVariability>,
    initial: Option<String>,
    description: String,
}

fn common(sv: Node) -> R<Common> {
    let name = sv.attribute("name").ok_or("no name attribute")?.to_string();
    let vr = int_attr(sv, "valueReference")?;
    if vr > u32::MAX as u64 {
        return Err(format!("valueReference={vr} does not fit 32 bits"));
    }
    let causality_text = sv.attribute("causality").unwrap_or("local").to_string();
    Ok(Common {
        name,
        vr: vr as u32,
        causality: causality(&causality_text)?,
        causality_text,
        variability: sv.attribute("variability").map(variability).transpose()?,
        initial: sv.attribute("initial").map(str::to_string),
        description: sv.attribute("description").unwrap_or("").to_string(),
    })
}

fn finish(c: Common, kind: ValueKind, body: Node, types: &HashMap<String, TypeDef>) -> R<Scalar> {
    let td = body.attribute("declaredType").and_then(|t| types.get(t)).cloned().unwrap_or_default();
    let default_var = if matches!(kind, ValueKind::F64 | ValueKind::F32) {
        FmiVariability::Continuous
    } else {
        FmiVariability::Discrete
    };
    Ok(Scalar::Ok(ModelVar {
        name: c.name,
        vr: c.vr,
        kind,
        causality: c.causality,
        variability: c.variability.unwrap_or(default_var),
        initial: c.initial,
        start: attr_f64(body, "start")?,
        min: attr_f64(body, "min")?.or(td.min),
        max: attr_f64(body, "max")?.or(td.max),
        unit: body.attribute("unit").map(str::to_string).or(td.unit).unwrap_or_default(),
        description: c.description,
    }))
}

fn scalar2(sv: Node, types: &HashMap<String, TypeDef>) -> R<Scalar> {
    let c = common(sv)?;
    let body = elements(sv).next().ok_or("no type element (Real, Integer, Boolean, String or Enumeration)")?;
    let kind = match body.tag_name().name() {
        "Real" => ValueKind::F64,
        "Integer" | "Enumeration" => ValueKind::I32,
        "Boolean" => ValueKind::Bool,
        other => {
            return Ok(Scalar::Unsupported {
                name: c.name,
                vr: c.vr,
                causality: c.causality_text,
                why: format!("type {other} is not supported (Real, Integer, Enumeration and Boolean are)"),
            })
        }
    };
    finish(c, kind, body, types)
}

fn scalar3(sv: Node, types: &HashMap<String, TypeDef>) -> R<Scalar> {
    let c = common(sv)?;
    let tag = sv.tag_name().name();
    let kind = match tag {
        "Float64" => ValueKind::F64,
        "Float32" => ValueKind::F32,
        "Int8" => ValueKind::I8,
        "UInt8" => ValueKind::U8,
        "Int16" => ValueKind::I16,
        "UInt16" => ValueKind::U16,
        "Int32" => ValueKind::I32,
        "UInt32" => ValueKind::U32,
        "Int64" | "Enumeration" => ValueKind::I64,
        "UInt64" => ValueKind::U64,
        "Boolean" => ValueKind::Bool,
        other => {
            return Ok(Scalar::Unsupported {
                name: c.name,
                vr: c.vr,
                causality: c.causality_text,
                why: format!(
                    "type {other} is not supported (Float64, Float32, Int8..Int64, UInt8..UInt64, Enumeration and Boolean are)"
                ),
            })
        }
    };
    if child(sv, "Dimension").is_some() {
        return Ok(Scalar::Unsupported {
            name: c.name,
            vr: c.vr,
            causality: c.causality_text,
            why: format!("it is an array ({tag} with <Dimension>); only scalar variables are supported"),
        });
    }
    finish(c, kind, sv, types)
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
        assert_eq!(m.version, FmiVersion::V2);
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
        assert_eq!(m.version, FmiVersion::V3);
        assert_eq!(m.cs.fixed_internal_step, Some(1e-3));
        assert!(!m.cs.can_handle_variable_step && m.cs.can_serialize_state);
        assert_eq!(m.vars.iter().map(|v| v.kind).collect::<Vec<_>>(), [ValueKind::F64, ValueKind::F32, ValueKind::U16]);
        assert_eq!(m.vars[2].variability, FmiVariability::Discrete);
        assert_eq!(m.unsupported.len(), 2);
        assert!(m.unsupported[0].2.contains("array"));
        assert_eq!(m.output_deps[&11], Some(vec![10]));
        assert_eq!(m.output_deps[&12], None);
    }

    #[test]
    fn versions_model_exchange_and_bad_attributes_are_refused_with_reasons() {
        let v1 = r#"<fmiModelDescription fmiVersion="1.0" modelName="m" guid="g"/>"#;
        assert_eq!(parse(v1), Err(ParseError::Version("1.0".into())));
        let me = r#"<fmiModelDescription fmiVersion="2.0" modelName="me" guid="g"><ModelExchange modelIdentifier="me"/><ModelVariables/></fmiModelDescription>"#;
        assert_eq!(parse(me), Err(ParseError::ModelExchangeOnly("me".into())));
        let bad = FMI2.replace(r#"valueReference="5""#, r#"valueReference="five""#);
        match parse(&bad) {
            Err(ParseError::Description(s)) => assert!(s.contains("'n'") && s.contains("five"), "{s}"),
            other => panic!("{other:?}"),
        }
        assert!(matches!(parse("<fmiModelDescription"), Err(ParseError::Xml(_))));
        let path = FMI2.replace(r#"modelIdentifier="m""#, r#"modelIdentifier="../m""#);
        assert!(matches!(parse(&path), Err(ParseError::Description(s)) if s.contains("not a file name")));
    }
}
