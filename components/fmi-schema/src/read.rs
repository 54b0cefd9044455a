//! `modelDescription.xml` → [`ModelDescription`]: the one reader (roxmltree, no DTD).
//!
//! What it guarantees of what it returns, beyond well-formed XML:
//! - **bounded**: at most [`ReadOptions::max_bytes`] bytes are read ([`MAX_BYTES`] by default);
//!   a larger file is refused with its size and the bound;
//! - **linear**: one pass over the document; `ModelStructure` references are resolved through
//!   tables, positions are computed by one forward scan (300 000 variables read in well under a
//!   second in release builds, see docs/fmi.md);
//! - **checked values**: every `start`, `min`, `max` and `nominal` is parsed in the variable's type:
//!   floats finite (`NaN`, `INF`, `1e400` as a start value are refused; `min`/`max` may be `INF` / `-INF`
//!   spelled out), integers exact and inside their type (`300` for an Int8 is refused), booleans
//!   `true`/`false`/`1`/`0`;
//! - **unique**: no two variables share a name or a value reference;
//! - **resolved**: FMI 2 `ModelStructure` indices and `derivative` indices become value references;
//!   every reference names an existing variable.
//!
//! Every error names the line and column of the element, the variable, the attribute, the value and
//! what is allowed ([`ReadError`]).

// A refused description is the cold path, and its error carries every fact (element, variable,
// attribute, value, allowed) as the project's errors do: its size is not worth a box.
#![allow(clippy::result_large_err)]

use crate::model::*;
use crate::FmiVersion;
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::io::Read;

/// Default bound on the size of a `modelDescription.xml`: 128 MiB (a description of 300 000
/// variables is about 40 MB).
pub const MAX_BYTES: u64 = 128 << 20;

/// Options of [`read_with`].
#[derive(Debug, Clone, Copy)]
pub struct ReadOptions {
    /// The largest document read, in bytes.
    pub max_bytes: u64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions { max_bytes: MAX_BYTES }
    }
}

/// Why a model description was refused: where (1-based line and column; (0, 0) for the whole
/// file) and what.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{kind}", if self.line > 0 { format!("{}:{}: ", self.line, self.column) } else { String::new() })]
pub struct ReadError {
    /// Line of the element (1-based; 0 = the file as a whole).
    pub line: u32,
    /// Column of the element (1-based; 0 = the file as a whole).
    pub column: u32,
    /// What is wrong.
    pub kind: ReadErrorKind,
}

/// What is wrong with a model description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReadErrorKind {
    /// Larger than the bound.
    #[error("the model description is larger than {limit} bytes (the bound of the reader); it has {size}{more}", more = if *.size > *.limit { " or more" } else { "" })]
    TooLarge {
        /// Bytes read before stopping (bound + 1 when it was cut off).
        size: u64,
        /// The bound.
        limit: u64,
    },
    /// Not UTF-8 text.
    #[error("not UTF-8 text: {why}")]
    NotText {
        /// The decoder's message.
        why: String,
    },
    /// The file could not be read.
    #[error("cannot read it: {why}")]
    Io {
        /// The I/O error.
        why: String,
    },
    /// Not well-formed XML.
    #[error("not well-formed XML: {why}")]
    Xml {
        /// The parser's message.
        why: String,
    },
    /// The root element is not `<fmiModelDescription>`.
    #[error("the root element is <{found}>, not <fmiModelDescription>")]
    Root {
        /// The root element found.
        found: String,
    },
    /// `fmiVersion` is neither 2.x nor 3.x.
    #[error("fmiVersion=\"{text}\" is not FMI 2.0 or FMI 3.0")]
    Version {
        /// The attribute.
        text: String,
    },
    /// A required attribute is absent.
    #[error("<{element}>{of} has no {attribute}", of = of(.variable))]
    Missing {
        /// The element.
        element: String,
        /// The variable it belongs to, if any.
        variable: Option<String>,
        /// The missing attribute.
        attribute: &'static str,
    },
    /// An attribute's value is not allowed.
    #[error("<{element}>{of} {attribute}=\"{value}\" is not allowed: {allowed}", of = of(.variable))]
    Bad {
        /// The element.
        element: String,
        /// The variable it belongs to, if any.
        variable: Option<String>,
        /// The attribute.
        attribute: String,
        /// Its text (cut to 80 characters).
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// An element that has no place here.
    #[error("<{element}> is not an element of <{parent}> (allowed: {allowed})")]
    Unexpected {
        /// The element.
        element: String,
        /// Its parent.
        parent: String,
        /// The elements allowed there.
        allowed: &'static str,
    },
    /// A required element is absent.
    #[error("there is no <{element}> element in <{parent}>")]
    NoElement {
        /// The element.
        element: &'static str,
        /// Where it is missing.
        parent: &'static str,
    },
    /// Two variables share a value reference.
    #[error("variable '{second}' has valueReference=\"{value_reference}\", which variable '{first}' (line {first_line}) already has; value references must be unique")]
    DuplicateValueReference {
        /// The value reference.
        value_reference: u32,
        /// The earlier variable.
        first: String,
        /// Its line.
        first_line: u32,
        /// The later variable.
        second: String,
    },
    /// Two variables share a name.
    #[error("a second variable is named '{name}' (the first is at line {first_line}); variable names must be unique")]
    DuplicateName {
        /// The name.
        name: String,
        /// Line of the first.
        first_line: u32,
    },
}

fn of(variable: &Option<String>) -> String {
    variable.as_ref().map(|v| format!(" of variable '{v}'")).unwrap_or_default()
}

fn cut(s: &str) -> String {
    match s.char_indices().nth(80) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// Read a model description with the default options.
pub fn read(xml: &str) -> Result<ModelDescription, ReadError> {
    read_with(xml, &ReadOptions::default())
}

/// Read at most `opt.max_bytes` bytes from `r` and parse them (the bound holds before anything is kept).
pub fn read_from(r: impl Read, opt: &ReadOptions) -> Result<ModelDescription, ReadError> {
    let whole = |kind| ReadError { line: 0, column: 0, kind };
    let mut bytes = Vec::new();
    r.take(opt.max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| whole(ReadErrorKind::Io { why: e.to_string() }))?;
    if bytes.len() as u64 > opt.max_bytes {
        return Err(whole(ReadErrorKind::TooLarge { size: bytes.len() as u64, limit: opt.max_bytes }));
    }
    let text = String::from_utf8(bytes).map_err(|e| whole(ReadErrorKind::NotText { why: e.to_string() }))?;
    read_with(&text, opt)
}

/// Read a model description.
pub fn read_with(xml: &str, opt: &ReadOptions) -> Result<ModelDescription, ReadError> {
    if xml.len() as u64 > opt.max_bytes {
        return Err(ReadError {
            line: 0,
            column: 0,
            kind: ReadErrorKind::TooLarge { size: xml.len() as u64, limit: opt.max_bytes },
        });
    }
    let doc = Document::parse(xml).map_err(|e| {
        let p = e.pos();
        ReadError { line: p.row, column: p.col, kind: ReadErrorKind::Xml { why: e.to_string() } }
    })?;
    Reader { xml, loc: std::cell::Cell::new((0, 1, 1)) }.description(&doc)
}

struct Reader<'x> {
    xml: &'x str,
    /// (byte offset, line, column) of the last position computed: positions move forward.
    loc: std::cell::Cell<(usize, u32, u32)>,
}

type R<T> = Result<T, ReadError>;

/// Float attribute classes: a start value must be finite; a bound may be `INF` spelled out.
#[derive(Clone, Copy, PartialEq)]
enum Use {
    Start,
    Bound,
}

impl<'x> Reader<'x> {
    /// (line, column) of byte `pos`: an incremental forward scan (linear over a document read in order).
    fn pos(&self, pos: usize) -> (u32, u32) {
        let (mut at, mut line, mut col) = self.loc.get();
        if pos < at {
            (at, line, col) = (0, 1, 1);
        }
        for c in self.xml[at..pos.min(self.xml.len())].chars() {
            if c == '\n' {
                line += 1;
                col = 1;
            } else {
                col += 1;
            }
        }
        at = pos.min(self.xml.len());
        self.loc.set((at, line, col));
        (line, col)
    }

    fn err(&self, n: Node, kind: ReadErrorKind) -> ReadError {
        let (line, column) = self.pos(n.range().start);
        ReadError { line, column, kind }
    }

    fn bad(&self, n: Node, var: Option<&str>, attribute: &str, value: &str, allowed: impl Into<String>) -> ReadError {
        self.err(
            n,
            ReadErrorKind::Bad {
                element: n.tag_name().name().to_string(),
                variable: var.map(str::to_string),
                attribute: attribute.to_string(),
                value: cut(value),
                allowed: allowed.into(),
            },
        )
    }

    fn missing(&self, n: Node, var: Option<&str>, attribute: &'static str) -> ReadError {
        self.err(
            n,
            ReadErrorKind::Missing {
                element: n.tag_name().name().to_string(),
                variable: var.map(str::to_string),
                attribute,
            },
        )
    }

    fn required<'a>(&self, n: Node<'a, '_>, var: Option<&str>, a: &'static str) -> R<&'a str> {
        n.attribute(a).ok_or_else(|| self.missing(n, var, a))
    }

    fn string(n: Node, a: &str) -> Option<String> {
        n.attribute(a).map(str::to_string)
    }

    fn flag(&self, n: Node, var: Option<&str>, a: &str) -> R<bool> {
        Ok(self.opt_bool(n, var, a)?.unwrap_or(false))
    }

    fn opt_bool(&self, n: Node, var: Option<&str>, a: &str) -> R<Option<bool>> {
        match n.attribute(a) {
            None => Ok(None),
            Some(t) => parse_bool(t).map(Some).ok_or_else(|| self.bad(n, var, a, t, "true or false")),
        }
    }

    fn uint<T: TryFrom<u64>>(&self, n: Node, var: Option<&str>, a: &str) -> R<Option<T>> {
        match n.attribute(a) {
            None => Ok(None),
            Some(t) => t
                .trim()
                .parse::<u64>()
                .ok()
                .and_then(|x| T::try_from(x).ok())
                .map(Some)
                .ok_or_else(|| self.bad(n, var, a, t, format!("an integer in [0, {}]", max_of::<T>()))),
        }
    }

    fn real(&self, n: Node, var: Option<&str>, a: &str, use_: Use) -> R<Option<f64>> {
        match n.attribute(a) {
            None => Ok(None),
            Some(t) => self.float_text(n, var, a, t, VarType::Float64, use_).map(Some),
        }
    }

    fn float_text(&self, n: Node, var: Option<&str>, a: &str, t: &str, ty: VarType, use_: Use) -> R<f64> {
        let s = t.trim();
        let explicit_inf = matches!(s, "INF" | "+INF" | "-INF" | "inf" | "+inf" | "-inf");
        let allowed = || match (use_, ty) {
            (Use::Start, VarType::Float32) => {
                "a finite Float32 number, |x| <= 3.4028235e38 (NaN, INF and overflowing numbers are not)".to_string()
            }
            (Use::Start, _) => {
                "a finite number, |x| <= 1.7976931348623157e308 (NaN, INF and overflowing numbers are not)".to_string()
            }
            (Use::Bound, _) => format!("a {} number or INF / -INF (NaN and overflowing numbers are not)", ty.name()),
        };
        let x = if explicit_inf {
            if s.starts_with('-') {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }
        } else {
            s.parse::<f64>().map_err(|_| self.bad(n, var, a, t, allowed()))?
        };
        let finite_ok = if ty == VarType::Float32 { x.abs() <= f32::MAX as f64 } else { x.is_finite() };
        let ok = finite_ok || (use_ == Use::Bound && explicit_inf);
        if !ok || x.is_nan() {
            return Err(self.bad(n, var, a, t, allowed()));
        }
        Ok(x)
    }

    fn value(&self, n: Node, var: Option<&str>, a: &str, t: &str, ty: VarType, use_: Use) -> R<Value> {
        if ty.is_float() {
            return self.float_text(n, var, a, t, ty, use_).map(Value::Float);
        }
        if let Some((lo, hi)) = ty.int_range() {
            let s = t.trim();
            let x = s.strip_prefix('+').unwrap_or(s).parse::<i128>().ok().filter(|x| (lo..=hi).contains(x));
            return match x {
                Some(x) if lo < 0 => Ok(Value::Int(x as i64)),
                Some(x) => Ok(Value::UInt(x as u64)),
                None => Err(self.bad(n, var, a, t, format!("a {} integer in [{lo}, {hi}]", ty.name()))),
            };
        }
        match ty {
            VarType::Boolean => {
                parse_bool(t).map(Value::Bool).ok_or_else(|| self.bad(n, var, a, t, "true, false, 1 or 0"))
            }
            VarType::String => Ok(Value::Str(t.to_string())),
            VarType::Binary => parse_hex(t)
                .map(Value::Bytes)
                .ok_or_else(|| self.bad(n, var, a, t, "hexadecimal bytes (an even number of 0-9, a-f, A-F)")),
            _ => Err(self.bad(n, var, a, t, format!("no {a} for a {}", ty.name()))),
        }
    }

    fn opt_value(&self, n: Node, var: Option<&str>, a: &str, ty: VarType, use_: Use) -> R<Option<Value>> {
        match n.attribute(a) {
            None => Ok(None),
            Some(t) => self.value(n, var, a, t, ty, use_).map(Some),
        }
    }

    fn type_attrs(&self, n: Node, var: Option<&str>, ty: VarType) -> R<TypeAttrs> {
        let numeric = ty.is_numeric();
        Ok(TypeAttrs {
            quantity: Self::string(n, "quantity"),
            unit: Self::string(n, "unit"),
            display_unit: Self::string(n, "displayUnit"),
            relative_quantity: self.flag(n, var, "relativeQuantity")?,
            unbounded: self.flag(n, var, "unbounded")?,
            min: if numeric { self.opt_value(n, var, "min", ty, Use::Bound)? } else { None },
            max: if numeric { self.opt_value(n, var, "max", ty, Use::Bound)? } else { None },
            nominal: if ty.is_float() { self.opt_value(n, var, "nominal", ty, Use::Start)? } else { None },
        })
    }

    fn description(&self, doc: &Document) -> R<ModelDescription> {
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(self.err(root, ReadErrorKind::Root { found: root.tag_name().name().to_string() }));
        }
        let vt = self.required(root, None, "fmiVersion")?;
        let v =
            FmiVersion::from_attribute(vt).ok_or_else(|| self.err(root, ReadErrorKind::Version { text: cut(vt) }))?;
        let mut md = ModelDescription {
            fmi_version: v,
            model_name: self.required(root, None, "modelName")?.to_string(),
            token: self.required(root, None, v.token_attribute())?.to_string(),
            description: Self::string(root, "description"),
            author: Self::string(root, "author"),
            version: Self::string(root, "version"),
            generation_tool: Self::string(root, "generationTool"),
            generation_date_and_time: Self::string(root, "generationDateAndTime"),
            variable_naming_convention: Self::string(root, "variableNamingConvention"),
            number_of_event_indicators: self.uint(root, None, "numberOfEventIndicators")?,
            ..Default::default()
        };
        let mut vars_node = None;
        let mut structure = None;
        for e in root.children().filter(Node::is_element) {
            match e.tag_name().name() {
                "ModelExchange" => md.interfaces.push(self.interface(e, v, InterfaceKind::ModelExchange)?),
                "CoSimulation" => md.interfaces.push(self.interface(e, v, InterfaceKind::CoSimulation)?),
                "ScheduledExecution" if v == FmiVersion::Fmi3 => {
                    md.interfaces.push(self.interface(e, v, InterfaceKind::ScheduledExecution)?)
                }
                "UnitDefinitions" => md.units = self.units(e)?,
                "TypeDefinitions" => md.types = self.types(e, v)?,
                "LogCategories" => {
                    md.log_categories = e
                        .children()
                        .filter(|c| c.has_tag_name("Category"))
                        .map(|c| {
                            Ok(LogCategory {
                                name: self.required(c, None, "name")?.to_string(),
                                description: Self::string(c, "description"),
                            })
                        })
                        .collect::<R<_>>()?
                }
                "DefaultExperiment" => {
                    md.default_experiment = Some(DefaultExperiment {
                        start_time: self.real(e, None, "startTime", Use::Start)?,
                        stop_time: self.real(e, None, "stopTime", Use::Start)?,
                        tolerance: self.real(e, None, "tolerance", Use::Start)?,
                        step_size: self.real(e, None, "stepSize", Use::Start)?,
                    })
                }
                "ModelVariables" => vars_node = Some(e),
                "ModelStructure" => structure = Some(e),
                "VendorAnnotations" | "Annotations" => {}
                _ => {
                    return Err(self.err(
                        e,
                        ReadErrorKind::Unexpected {
                            element: cut(e.tag_name().name()),
                            parent: "fmiModelDescription".into(),
                            allowed: "ModelExchange, CoSimulation, ScheduledExecution (FMI 3), UnitDefinitions, \
                                      TypeDefinitions, LogCategories, DefaultExperiment, VendorAnnotations / \
                                      Annotations, ModelVariables, ModelStructure",
                        },
                    ))
                }
            }
        }
        let vars_node = vars_node.ok_or_else(|| {
            self.err(root, ReadErrorKind::NoElement { element: "ModelVariables", parent: "fmiModelDescription" })
        })?;
        // FMI 2: the value reference of each 1-based index (ModelStructure and `derivative` refer by index).
        let mut index_vr = Vec::new();
        let mut derivative_index: Vec<(usize, Node, u64)> = Vec::new();
        let mut by_vr: HashMap<u32, usize> = HashMap::new();
        let mut by_name: HashMap<&str, usize> = HashMap::new();
        for e in vars_node.children().filter(Node::is_element) {
            let var = match v {
                FmiVersion::Fmi2 => {
                    if e.tag_name().name() != "ScalarVariable" {
                        return Err(self.err(
                            e,
                            ReadErrorKind::Unexpected {
                                element: cut(e.tag_name().name()),
                                parent: "ModelVariables".into(),
                                allowed: "ScalarVariable",
                            },
                        ));
                    }
                    let (var, deriv) = self.scalar2(e)?;
                    if let Some(d) = deriv {
                        derivative_index.push((md.variables.len(), e, d));
                    }
                    var
                }
                FmiVersion::Fmi3 => self.variable3(e)?,
            };
            let i = md.variables.len();
            if let Some(&j) = by_vr.get(&var.value_reference) {
                let first = &md.variables[j];
                return Err(self.err(
                    e,
                    ReadErrorKind::DuplicateValueReference {
                        value_reference: var.value_reference,
                        first: first.name.clone(),
                        first_line: first.position.0,
                        second: var.name.clone(),
                    },
                ));
            }
            if let Some(&j) = by_name.get(e.attribute("name").unwrap_or_default()) {
                return Err(self.err(
                    e,
                    ReadErrorKind::DuplicateName { name: cut(&var.name), first_line: md.variables[j].position.0 },
                ));
            }
            by_vr.insert(var.value_reference, i);
            by_name.insert(e.attribute("name").unwrap_or_default(), i);
            index_vr.push(var.value_reference);
            md.variables.push(var);
        }
        for (i, e, d) in derivative_index {
            let vr = self.index_to_vr(e, Some(&md.variables[i].name), "derivative", &d.to_string(), &index_vr)?;
            md.variables[i].derivative = Some(vr);
        }
        if v == FmiVersion::Fmi3 {
            for (var, e) in md.variables.iter().zip(vars_node.children().filter(Node::is_element)) {
                let refs = var.derivative.iter().chain(&var.clocks).copied().chain(var.dimensions.iter().filter_map(
                    |d| match d {
                        Dimension::Parameter(vr) => Some(*vr),
                        Dimension::Fixed(_) => None,
                    },
                ));
                for r in refs {
                    if !by_vr.contains_key(&r) {
                        return Err(self.bad(
                            e,
                            Some(&var.name),
                            "derivative, clocks or Dimension valueReference",
                            &r.to_string(),
                            "the value reference of a variable of this model description",
                        ));
                    }
                }
            }
        }
        if let Some(s) = structure {
            md.model_structure = self.structure(s, v, &index_vr, &by_vr)?;
        }
        Ok(md)
    }

    fn index_to_vr(&self, n: Node, var: Option<&str>, a: &str, t: &str, index_vr: &[u32]) -> R<u32> {
        t.trim()
            .parse::<usize>()
            .ok()
            .and_then(|i| i.checked_sub(1))
            .and_then(|i| index_vr.get(i).copied())
            .ok_or_else(|| self.bad(n, var, a, t, format!("an index of ModelVariables, in 1..={}", index_vr.len())))
    }

    fn interface(&self, n: Node, v: FmiVersion, kind: InterfaceKind) -> R<Interface> {
        let id = self.required(n, None, "modelIdentifier")?;
        if id.is_empty() || id.contains(['/', '\\', '\0']) || id.contains("..") {
            return Err(self.bad(n, None, "modelIdentifier", id, "a file name (not empty, no '/', '\\', '..' or NUL)"));
        }
        let mut i = Interface::new(kind, id);
        let f = |a| self.flag(n, None, a);
        let (state, ser, dd) = match v {
            FmiVersion::Fmi2 => ("canGetAndSetFMUstate", "canSerializeFMUstate", "providesDirectionalDerivative"),
            FmiVersion::Fmi3 => ("canGetAndSetFMUState", "canSerializeFMUState", "providesDirectionalDerivatives"),
        };
        i.needs_execution_tool = f("needsExecutionTool")?;
        i.can_be_instantiated_only_once_per_process = f("canBeInstantiatedOnlyOncePerProcess")?;
        i.can_not_use_memory_management_functions = f("canNotUseMemoryManagementFunctions")?;
        i.can_get_and_set_fmu_state = f(state)?;
        i.can_serialize_fmu_state = f(ser)?;
        i.provides_directional_derivatives = f(dd)?;
        i.provides_adjoint_derivatives = f("providesAdjointDerivatives")?;
        i.provides_per_element_dependencies = f("providesPerElementDependencies")?;
        i.can_handle_variable_communication_step_size = f("canHandleVariableCommunicationStepSize")?;
        i.fixed_internal_step_size = self.real(n, None, "fixedInternalStepSize", Use::Start)?;
        i.max_output_derivative_order = self.uint(n, None, "maxOutputDerivativeOrder")?;
        i.recommended_intermediate_input_smoothness = match n.attribute("recommendedIntermediateInputSmoothness") {
            None => None,
            Some(t) => Some(
                t.trim()
                    .parse::<i32>()
                    .map_err(|_| self.bad(n, None, "recommendedIntermediateInputSmoothness", t, "a 32-bit integer"))?,
            ),
        };
        i.can_interpolate_inputs = f("canInterpolateInputs")?;
        i.can_run_asynchronuously = f("canRunAsynchronuously")?;
        i.provides_intermediate_update = f("providesIntermediateUpdate")?;
        i.might_return_early_from_do_step = f("mightReturnEarlyFromDoStep")?;
        i.can_return_early_after_intermediate_update = f("canReturnEarlyAfterIntermediateUpdate")?;
        i.has_event_mode = self.opt_bool(n, None, "hasEventMode")?;
        i.provides_evaluate_discrete_states = f("providesEvaluateDiscreteStates")?;
        i.completed_integrator_step_not_needed = f("completedIntegratorStepNotNeeded")?;
        i.needs_completed_integrator_step = f("needsCompletedIntegratorStep")?;
        Ok(i)
    }

    fn units(&self, n: Node) -> R<Vec<Unit>> {
        let mut out = Vec::new();
        for u in n.children().filter(|c| c.has_tag_name("Unit")) {
            let mut unit = Unit { name: self.required(u, None, "name")?.to_string(), ..Default::default() };
            for c in u.children().filter(Node::is_element) {
                match c.tag_name().name() {
                    "BaseUnit" => {
                        let mut b = BaseUnit::default();
                        for (k, name) in BASE_UNIT_NAMES.iter().enumerate() {
                            if let Some(t) = c.attribute(*name) {
                                b.exponents[k] = t
                                    .trim()
                                    .parse()
                                    .map_err(|_| self.bad(c, None, name, t, "a 32-bit integer exponent"))?;
                            }
                        }
                        b.factor = self.real(c, None, "factor", Use::Start)?;
                        b.offset = self.real(c, None, "offset", Use::Start)?;
                        unit.base_unit = Some(b);
                    }
                    "DisplayUnit" => unit.display_units.push(DisplayUnit {
                        name: self.required(c, None, "name")?.to_string(),
                        factor: self.real(c, None, "factor", Use::Start)?,
                        offset: self.real(c, None, "offset", Use::Start)?,
                        inverse: self.flag(c, None, "inverse")?,
                    }),
                    _ => {}
                }
            }
            out.push(unit);
        }
        Ok(out)
    }

    fn types(&self, n: Node, v: FmiVersion) -> R<Vec<TypeDef>> {
        let mut out = Vec::new();
        for t in n.children().filter(Node::is_element) {
            let (body, ty) = match v {
                FmiVersion::Fmi2 => {
                    let Some(body) = t.children().find(Node::is_element) else {
                        return Err(self.err(
                            t,
                            ReadErrorKind::NoElement {
                                element: "Real, Integer, Boolean, String or Enumeration",
                                parent: "SimpleType",
                            },
                        ));
                    };
                    (body, VarType::from_element(v, body.tag_name().name()))
                }
                FmiVersion::Fmi3 => {
                    (t, t.tag_name().name().strip_suffix("Type").and_then(|s| VarType::from_element(v, s)))
                }
            };
            let ty = ty.ok_or_else(|| {
                self.err(
                    body,
                    ReadErrorKind::Unexpected {
                        element: cut(body.tag_name().name()),
                        parent: "TypeDefinitions".into(),
                        allowed: "FMI 2: SimpleType with Real, Integer, Boolean, String, Enumeration; FMI 3: Float32Type … EnumerationType",
                    },
                )
            })?;
            let name = self.required(t, None, "name")?.to_string();
            let mut items = Vec::new();
            for it in body.children().filter(|c| c.has_tag_name("Item")) {
                let vt = self.required(it, None, "value")?;
                items.push(EnumItem {
                    name: self.required(it, None, "name")?.to_string(),
                    value: vt.trim().parse().map_err(|_| self.bad(it, None, "value", vt, "a 64-bit integer"))?,
                    description: Self::string(it, "description"),
                });
            }
            out.push(TypeDef {
                description: Self::string(t, "description"),
                attrs: self.type_attrs(body, Some(&name), ty)?,
                name,
                ty,
                items,
            });
        }
        Ok(out)
    }

    fn common(&self, e: Node, ty: VarType, body: Node) -> R<Variable> {
        let name = self.required(e, None, "name")?;
        let var = Some(name);
        let vrt = self.required(e, var, "valueReference")?;
        let vr = vrt
            .trim()
            .parse::<u32>()
            .map_err(|_| self.bad(e, var, "valueReference", vrt, "an integer in [0, 4294967295]"))?;
        let causality = match e.attribute("causality") {
            None => Causality::Local,
            Some(t) => Causality::ALL.into_iter().find(|c| c.text() == t).ok_or_else(|| {
                self.bad(
                    e,
                    var,
                    "causality",
                    t,
                    "parameter, calculatedParameter, structuralParameter, input, output, local or independent",
                )
            })?,
        };
        let variability_attr = match e.attribute("variability") {
            None => None,
            Some(t) => Some(Variability::ALL.into_iter().find(|c| c.text() == t).ok_or_else(|| {
                self.bad(e, var, "variability", t, "constant, fixed, tunable, discrete or continuous")
            })?),
        };
        let initial = match e.attribute("initial") {
            None => None,
            Some(t) => Some(
                Initial::ALL
                    .into_iter()
                    .find(|c| c.text() == t)
                    .ok_or_else(|| self.bad(e, var, "initial", t, "exact, approx or calculated"))?,
            ),
        };
        let mut v = Variable::new(name, vr, ty);
        v.position = self.pos(e.range().start);
        v.causality = causality;
        v.variability_attr = variability_attr;
        v.initial = initial;
        v.description = Self::string(e, "description");
        v.declared_type = Self::string(body, "declaredType");
        v.attrs = self.type_attrs(body, var, ty)?;
        v.can_handle_multiple_set_per_time_instant = self.opt_bool(e, var, "canHandleMultipleSetPerTimeInstant")?;
        Ok(v)
    }

    /// An FMI 2 `<ScalarVariable>` and its `derivative` index, if any.
    fn scalar2(&self, e: Node) -> R<(Variable, Option<u64>)> {
        let body = e.children().find(Node::is_element).ok_or_else(|| {
            self.err(
                e,
                ReadErrorKind::NoElement {
                    element: "Real, Integer, Boolean, String or Enumeration",
                    parent: "ScalarVariable",
                },
            )
        })?;
        let ty = VarType::from_element(FmiVersion::Fmi2, body.tag_name().name()).ok_or_else(|| {
            self.err(
                body,
                ReadErrorKind::Unexpected {
                    element: cut(body.tag_name().name()),
                    parent: "ScalarVariable".into(),
                    allowed: "Real, Integer, Boolean, String, Enumeration",
                },
            )
        })?;
        let mut v = self.common(e, ty, body)?;
        if let Some(t) = body.attribute("start") {
            v.start = vec![self.value(body, Some(&v.name), "start", t, ty, Use::Start)?];
        }
        let deriv = self.uint::<u64>(body, Some(&v.name), "derivative")?;
        Ok((v, deriv))
    }

    fn variable3(&self, e: Node) -> R<Variable> {
        let ty = VarType::from_element(FmiVersion::Fmi3, e.tag_name().name()).ok_or_else(|| {
            self.err(
                e,
                ReadErrorKind::Unexpected {
                    element: cut(e.tag_name().name()),
                    parent: "ModelVariables".into(),
                    allowed: "Float32, Float64, Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Boolean, \
                              String, Binary, Clock, Enumeration",
                },
            )
        })?;
        let mut v = self.common(e, ty, e)?;
        let var = Some(v.name.as_str());
        for c in e.children().filter(Node::is_element) {
            match c.tag_name().name() {
                "Dimension" => {
                    let d = match (c.attribute("start"), c.attribute("valueReference")) {
                        (Some(t), None) => Dimension::Fixed(
                            t.trim()
                                .parse::<u64>()
                                .map_err(|_| self.bad(c, var, "start", t, "a non-negative integer"))?,
                        ),
                        (None, Some(t)) => Dimension::Parameter(
                            t.trim()
                                .parse::<u32>()
                                .map_err(|_| self.bad(c, var, "valueReference", t, "an integer in [0, 4294967295]"))?,
                        ),
                        _ => {
                            return Err(self.bad(
                                c,
                                var,
                                "start / valueReference",
                                "",
                                "exactly one of start or valueReference",
                            ))
                        }
                    };
                    v.dimensions.push(d);
                }
                "Start" if matches!(ty, VarType::String | VarType::Binary) => {
                    let t = self.required(c, var, "value")?;
                    v.start.push(self.value(c, var, "value", t, ty, Use::Start)?);
                }
                _ => {}
            }
        }
        if let Some(t) = e.attribute("start") {
            if matches!(ty, VarType::String | VarType::Binary | VarType::Clock) {
                return Err(self.bad(
                    e,
                    var,
                    "start",
                    t,
                    format!("no start attribute on a {} (FMI 3 uses <Start value=\"…\"/>)", ty.name()),
                ));
            }
            for w in t.split_ascii_whitespace() {
                v.start.push(self.value(e, var, "start", w, ty, Use::Start)?);
            }
            if v.start.is_empty() {
                return Err(self.bad(
                    e,
                    var,
                    "start",
                    t,
                    format!("a {} value (or a list of them for an array)", ty.name()),
                ));
            }
        }
        if v.start.len() > 1 && !v.is_array() {
            return Err(self.bad(
                e,
                var,
                "start",
                e.attribute("start").unwrap_or("<Start>…"),
                "one value for a scalar variable",
            ));
        }
        if let Some(t) = e.attribute("derivative") {
            v.derivative = Some(t.trim().parse().map_err(|_| self.bad(e, var, "derivative", t, "a value reference"))?);
        }
        if let Some(t) = e.attribute("clocks") {
            for w in t.split_ascii_whitespace() {
                v.clocks
                    .push(w.parse().map_err(|_| self.bad(e, var, "clocks", t, "value references of Clock variables"))?);
            }
        }
        if ty == VarType::Clock {
            v.clock = Some(ClockAttrs {
                can_be_deactivated: self.flag(e, var, "canBeDeactivated")?,
                priority: self.uint(e, var, "priority")?,
                interval_variability: Self::string(e, "intervalVariability"),
                interval_decimal: self.real(e, var, "intervalDecimal", Use::Start)?,
                shift_decimal: self.real(e, var, "shiftDecimal", Use::Start)?,
                supports_fraction: self.flag(e, var, "supportsFraction")?,
                resolution: self.uint(e, var, "resolution")?,
                interval_counter: self.uint(e, var, "intervalCounter")?,
                shift_counter: self.uint(e, var, "shiftCounter")?,
            });
        }
        Ok(v)
    }

    fn structure(&self, s: Node, v: FmiVersion, index_vr: &[u32], by_vr: &HashMap<u32, usize>) -> R<ModelStructure> {
        let mut ms = ModelStructure::default();
        let entries: Vec<(Node, &str)> = match v {
            FmiVersion::Fmi2 => s
                .children()
                .filter(Node::is_element)
                .flat_map(|sec| {
                    let name = sec.tag_name().name();
                    sec.children().filter(|u| u.has_tag_name("Unknown")).map(move |u| (u, name))
                })
                .collect(),
            FmiVersion::Fmi3 => s.children().filter(Node::is_element).map(|u| (u, u.tag_name().name())).collect(),
        };
        for (u, section) in entries {
            let list = match (v, section) {
                (FmiVersion::Fmi2, "Outputs") | (FmiVersion::Fmi3, "Output") => &mut ms.outputs,
                (FmiVersion::Fmi2, "Derivatives") | (FmiVersion::Fmi3, "ContinuousStateDerivative") => {
                    &mut ms.derivatives
                }
                (FmiVersion::Fmi3, "ClockedState") => &mut ms.clocked_states,
                (FmiVersion::Fmi2, "InitialUnknowns") | (FmiVersion::Fmi3, "InitialUnknown") => {
                    &mut ms.initial_unknowns
                }
                (FmiVersion::Fmi3, "EventIndicator") => &mut ms.event_indicators,
                _ => continue,
            };
            let refer = |a: &str, t: &str| -> R<u32> {
                match v {
                    FmiVersion::Fmi2 => self.index_to_vr(u, None, a, t, index_vr),
                    FmiVersion::Fmi3 => {
                        t.trim().parse::<u32>().ok().filter(|vr| by_vr.contains_key(vr)).ok_or_else(|| {
                            self.bad(u, None, a, t, "the value reference of a variable of this model description")
                        })
                    }
                }
            };
            let key = match v {
                FmiVersion::Fmi2 => "index",
                FmiVersion::Fmi3 => "valueReference",
            };
            let value_reference =
                refer(key, self.required(u, None, if v == FmiVersion::Fmi2 { "index" } else { "valueReference" })?)?;
            let dependencies = match u.attribute("dependencies") {
                None => None,
                Some(t) => Some(t.split_ascii_whitespace().map(|w| refer("dependencies", w)).collect::<R<Vec<u32>>>()?),
            };
            let dependencies_kind = u
                .attribute("dependenciesKind")
                .map(|t| t.split_ascii_whitespace().map(str::to_string).collect::<Vec<_>>());
            if let (Some(d), Some(k)) = (&dependencies, &dependencies_kind) {
                if d.len() != k.len() {
                    return Err(self.bad(
                        u,
                        None,
                        "dependenciesKind",
                        u.attribute("dependenciesKind").unwrap_or_default(),
                        format!("one kind per dependency ({} dependencies)", d.len()),
                    ));
                }
            }
            list.push(Unknown { value_reference, dependencies, dependencies_kind });
        }
        Ok(ms)
    }
}

fn max_of<T: TryFrom<u64>>() -> u64 {
    [u64::MAX, u32::MAX as u64, u16::MAX as u64, u8::MAX as u64]
        .into_iter()
        .find(|&m| T::try_from(m).is_ok())
        .unwrap_or(0)
}

fn parse_bool(t: &str) -> Option<bool> {
    match t.trim() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

fn parse_hex(t: &str) -> Option<Vec<u8>> {
    let s = t.trim();
    let s = s.strip_prefix("0x").or_else(|| s.strip_prefix("0X")).unwrap_or(s);
    if s.len() & 1 == 1 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).ok()).collect()
}
