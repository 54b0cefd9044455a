//! The model description of FMI 2.0 and FMI 3.0 as data.
//!
//! One set of types for both versions. Where the versions differ the type holds
//! the union and the reader and writer map it:
//!
//! | concept | FMI 2.0 | FMI 3.0 | here |
//! |---------|---------|---------|------|
//! | variable | `<ScalarVariable><Real …/></ScalarVariable>` | `<Float64 …/>` | [`Variable`] with [`VarType`] |
//! | types | `Real`, `Integer`, `Boolean`, `String`, `Enumeration` | `Float32/64`, `Int8`…`UInt64`, `Boolean`, `String`, `Binary`, `Clock`, `Enumeration` | [`VarType`] (FMI 2 `Real` = `Float64`, `Integer` = `Int32`) |
//! | instance token | `guid` | `instantiationToken` | [`ModelDescription::token`] |
//! | `ModelStructure` references | 1-based index into `ModelVariables` | value reference | value references ([`Unknown::value_reference`]); the FMI 2 reader and writer convert |
//! | arrays | — | `<Dimension start="n"/>` or `valueReference` of a structural parameter | [`Variable::dimensions`] |
//! | interfaces | `ModelExchange`, `CoSimulation` | and `ScheduledExecution` | [`Interface`] with its [`InterfaceKind`] |
//!
//! Attributes that are absent stay `None` (or `false` for capability flags, whose
//! default is false in both standards): the writer writes what is given, so a
//! description read and written again keeps its attributes.

use crate::FmiVersion;

/// One `modelDescription.xml`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelDescription {
    /// `fmiVersion` (the writer writes `2.0` / `3.0`).
    pub fmi_version: FmiVersion,
    /// `modelName`.
    pub model_name: String,
    /// FMI 2 `guid`, FMI 3 `instantiationToken`.
    pub token: String,
    /// `description`.
    pub description: Option<String>,
    /// `author`.
    pub author: Option<String>,
    /// `version` (of the model).
    pub version: Option<String>,
    /// `generationTool`.
    pub generation_tool: Option<String>,
    /// `generationDateAndTime`.
    pub generation_date_and_time: Option<String>,
    /// `variableNamingConvention` (`flat` or `structured`).
    pub variable_naming_convention: Option<String>,
    /// FMI 2 `numberOfEventIndicators`.
    pub number_of_event_indicators: Option<u32>,
    /// `<ModelExchange>`, `<CoSimulation>`, `<ScheduledExecution>` in that order (each at most once).
    pub interfaces: Vec<Interface>,
    /// `UnitDefinitions`.
    pub units: Vec<Unit>,
    /// `TypeDefinitions`.
    pub types: Vec<TypeDef>,
    /// `LogCategories`.
    pub log_categories: Vec<LogCategory>,
    /// `DefaultExperiment`.
    pub default_experiment: Option<DefaultExperiment>,
    /// `ModelVariables` in document order.
    pub variables: Vec<Variable>,
    /// `ModelStructure`.
    pub model_structure: ModelStructure,
}

impl ModelDescription {
    /// The interface of `kind`, if declared.
    pub fn interface(&self, kind: InterfaceKind) -> Option<&Interface> {
        self.interfaces.iter().find(|i| i.kind == kind)
    }
    /// The `<CoSimulation>` interface, if declared.
    pub fn co_simulation(&self) -> Option<&Interface> {
        self.interface(InterfaceKind::CoSimulation)
    }
    /// The unit called `name`, if defined.
    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.units.iter().find(|u| u.name == name)
    }
    /// The type definition called `name`, if defined.
    pub fn type_def(&self, name: &str) -> Option<&TypeDef> {
        self.types.iter().find(|t| t.name == name)
    }
}

/// Which interface an [`Interface`] element describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InterfaceKind {
    /// `<ModelExchange>`.
    ModelExchange,
    /// `<CoSimulation>`.
    CoSimulation,
    /// `<ScheduledExecution>` (FMI 3).
    ScheduledExecution,
}

impl InterfaceKind {
    /// The element name.
    pub fn element(self) -> &'static str {
        match self {
            InterfaceKind::ModelExchange => "ModelExchange",
            InterfaceKind::CoSimulation => "CoSimulation",
            InterfaceKind::ScheduledExecution => "ScheduledExecution",
        }
    }
}

/// A `<ModelExchange>`, `<CoSimulation>` or `<ScheduledExecution>` element: the
/// common attributes and those of each kind (flags absent = false). FMI 2 spells
/// the state flags `canGetAndSetFMUstate` / `canSerializeFMUstate`, FMI 3
/// `…FMUState`; FMI 2 `providesDirectionalDerivative` is FMI 3 `providesDirectionalDerivatives`.
#[derive(Debug, Clone, PartialEq)]
pub struct Interface {
    /// Which interface.
    pub kind: InterfaceKind,
    /// `modelIdentifier`: the binary's file stem.
    pub model_identifier: String,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: bool,
    /// FMI 2 `canNotUseMemoryManagementFunctions`.
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate` / `canGetAndSetFMUState`.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate` / `canSerializeFMUState`.
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative(s)`.
    pub provides_directional_derivatives: bool,
    /// FMI 3 `providesAdjointDerivatives`.
    pub provides_adjoint_derivatives: bool,
    /// FMI 3 `providesPerElementDependencies`.
    pub provides_per_element_dependencies: bool,
    /// Co-Simulation `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_communication_step_size: bool,
    /// FMI 3 Co-Simulation `fixedInternalStepSize` \[s\].
    pub fixed_internal_step_size: Option<f64>,
    /// Co-Simulation `maxOutputDerivativeOrder`.
    pub max_output_derivative_order: Option<u32>,
    /// FMI 3 Co-Simulation `recommendedIntermediateInputSmoothness`.
    pub recommended_intermediate_input_smoothness: Option<i32>,
    /// FMI 2 Co-Simulation `canInterpolateInputs`.
    pub can_interpolate_inputs: bool,
    /// FMI 2 Co-Simulation `canRunAsynchronuously` (sic).
    pub can_run_asynchronuously: bool,
    /// FMI 3 Co-Simulation `providesIntermediateUpdate`.
    pub provides_intermediate_update: bool,
    /// FMI 3 Co-Simulation `mightReturnEarlyFromDoStep`.
    pub might_return_early_from_do_step: bool,
    /// FMI 3 Co-Simulation `canReturnEarlyAfterIntermediateUpdate`.
    pub can_return_early_after_intermediate_update: bool,
    /// FMI 3 Co-Simulation `hasEventMode` (`Some(false)` is written out).
    pub has_event_mode: Option<bool>,
    /// FMI 3 Model Exchange / Co-Simulation `providesEvaluateDiscreteStates`.
    pub provides_evaluate_discrete_states: bool,
    /// FMI 2 Model Exchange `completedIntegratorStepNotNeeded`.
    pub completed_integrator_step_not_needed: bool,
    /// FMI 3 Model Exchange `needsCompletedIntegratorStep`.
    pub needs_completed_integrator_step: bool,
}

impl Interface {
    /// An interface of `kind` with every flag false.
    pub fn new(kind: InterfaceKind, model_identifier: impl Into<String>) -> Interface {
        Interface {
            kind,
            model_identifier: model_identifier.into(),
            needs_execution_tool: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: false,
            can_get_and_set_fmu_state: false,
            can_serialize_fmu_state: false,
            provides_directional_derivatives: false,
            provides_adjoint_derivatives: false,
            provides_per_element_dependencies: false,
            can_handle_variable_communication_step_size: false,
            fixed_internal_step_size: None,
            max_output_derivative_order: None,
            recommended_intermediate_input_smoothness: None,
            can_interpolate_inputs: false,
            can_run_asynchronuously: false,
            provides_intermediate_update: false,
            might_return_early_from_do_step: false,
            can_return_early_after_intermediate_update: false,
            has_event_mode: None,
            provides_evaluate_discrete_states: false,
            completed_integrator_step_not_needed: false,
            needs_completed_integrator_step: false,
        }
    }
}

/// A `<Unit>` of `UnitDefinitions`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Unit {
    /// `name`.
    pub name: String,
    /// `<BaseUnit>`: SI exponents, factor and offset (`value_SI = factor·value + offset`).
    pub base_unit: Option<BaseUnit>,
    /// `<DisplayUnit>`s.
    pub display_units: Vec<DisplayUnit>,
}

/// SI exponents of a unit: kg, m, s, A, K, mol, cd, rad; `factor` and `offset` (absent = 1 and 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BaseUnit {
    /// Exponents in the order kg, m, s, A, K, mol, cd, rad (0 = absent).
    pub exponents: [i32; 8],
    /// `factor`.
    pub factor: Option<f64>,
    /// `offset`.
    pub offset: Option<f64>,
}

/// The attribute names of [`BaseUnit::exponents`], in order.
pub const BASE_UNIT_NAMES: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

/// A `<DisplayUnit>`: `value_display = factor·value_unit + offset`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DisplayUnit {
    /// `name`.
    pub name: String,
    /// `factor`.
    pub factor: Option<f64>,
    /// `offset`.
    pub offset: Option<f64>,
    /// FMI 3 `inverse`.
    pub inverse: bool,
}

/// A `<Category>` of `LogCategories`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LogCategory {
    /// `name`.
    pub name: String,
    /// `description`.
    pub description: Option<String>,
}

/// `<DefaultExperiment>` (times in s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    /// `startTime`.
    pub start_time: Option<f64>,
    /// `stopTime`.
    pub stop_time: Option<f64>,
    /// `tolerance`.
    pub tolerance: Option<f64>,
    /// `stepSize`.
    pub step_size: Option<f64>,
}

/// The type of a variable or type definition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum VarType {
    /// FMI 3 `Float32`.
    Float32,
    /// FMI 3 `Float64`, FMI 2 `Real`.
    Float64,
    /// FMI 3 `Int8`.
    Int8,
    /// FMI 3 `UInt8`.
    UInt8,
    /// FMI 3 `Int16`.
    Int16,
    /// FMI 3 `UInt16`.
    UInt16,
    /// FMI 3 `Int32`, FMI 2 `Integer`.
    Int32,
    /// FMI 3 `UInt32`.
    UInt32,
    /// FMI 3 `Int64`.
    Int64,
    /// FMI 3 `UInt64`.
    UInt64,
    /// `Boolean`.
    Boolean,
    /// `String`.
    String,
    /// FMI 3 `Binary`.
    Binary,
    /// FMI 3 `Clock`.
    Clock,
    /// `Enumeration` (FMI 2: exchanged as `fmi2Integer`, FMI 3: as `fmi3Int64`).
    Enumeration,
}

impl VarType {
    /// Every type, in the order of the table above.
    pub const ALL: [VarType; 15] = [
        VarType::Float32,
        VarType::Float64,
        VarType::Int8,
        VarType::UInt8,
        VarType::Int16,
        VarType::UInt16,
        VarType::Int32,
        VarType::UInt32,
        VarType::Int64,
        VarType::UInt64,
        VarType::Boolean,
        VarType::String,
        VarType::Binary,
        VarType::Clock,
        VarType::Enumeration,
    ];

    /// The element name in FMI `v` (`None`: the type does not exist in that version).
    pub fn element(self, v: FmiVersion) -> Option<&'static str> {
        Some(match (v, self) {
            (FmiVersion::Fmi2, VarType::Float64) => "Real",
            (FmiVersion::Fmi2, VarType::Int32) => "Integer",
            (FmiVersion::Fmi2, VarType::Boolean) => "Boolean",
            (FmiVersion::Fmi2, VarType::String) => "String",
            (FmiVersion::Fmi2, VarType::Enumeration) => "Enumeration",
            (FmiVersion::Fmi2, _) => return None,
            (FmiVersion::Fmi3, t) => t.name3(),
        })
    }

    fn name3(self) -> &'static str {
        match self {
            VarType::Float32 => "Float32",
            VarType::Float64 => "Float64",
            VarType::Int8 => "Int8",
            VarType::UInt8 => "UInt8",
            VarType::Int16 => "Int16",
            VarType::UInt16 => "UInt16",
            VarType::Int32 => "Int32",
            VarType::UInt32 => "UInt32",
            VarType::Int64 => "Int64",
            VarType::UInt64 => "UInt64",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Binary => "Binary",
            VarType::Clock => "Clock",
            VarType::Enumeration => "Enumeration",
        }
    }

    /// The type of element `name` in FMI `v`.
    pub fn from_element(v: FmiVersion, name: &str) -> Option<VarType> {
        VarType::ALL.into_iter().find(|t| t.element(v) == Some(name))
    }

    /// Name of the type for messages (the FMI 3 name; FMI 2 `Real` is `Float64`).
    pub fn name(self) -> &'static str {
        self.name3()
    }

    /// Float32 or Float64.
    pub fn is_float(self) -> bool {
        matches!(self, VarType::Float32 | VarType::Float64)
    }

    /// An integer type or Enumeration.
    pub fn is_integer(self) -> bool {
        self.int_range().is_some()
    }

    /// `[min, max]` of an integer type (Enumeration: that of the type it is exchanged as in FMI `v`).
    pub fn int_range(self) -> Option<(i128, i128)> {
        Some(match self {
            VarType::Int8 => (i8::MIN as i128, i8::MAX as i128),
            VarType::UInt8 => (0, u8::MAX as i128),
            VarType::Int16 => (i16::MIN as i128, i16::MAX as i128),
            VarType::UInt16 => (0, u16::MAX as i128),
            VarType::Int32 => (i32::MIN as i128, i32::MAX as i128),
            VarType::UInt32 => (0, u32::MAX as i128),
            VarType::Int64 | VarType::Enumeration => (i64::MIN as i128, i64::MAX as i128),
            VarType::UInt64 => (0, u64::MAX as i128),
            _ => return None,
        })
    }

    /// Float32/64 and integer types: those with `min`, `max` (and `unit`, floats only).
    pub fn is_numeric(self) -> bool {
        self.is_float() || self.is_integer()
    }
}

/// `causality`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    /// `parameter`.
    Parameter,
    /// `calculatedParameter`.
    CalculatedParameter,
    /// FMI 3 `structuralParameter`.
    StructuralParameter,
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `local` (the default).
    Local,
    /// `independent` (the time).
    Independent,
}

impl Causality {
    /// Every causality.
    pub const ALL: [Causality; 7] = [
        Causality::Parameter,
        Causality::CalculatedParameter,
        Causality::StructuralParameter,
        Causality::Input,
        Causality::Output,
        Causality::Local,
        Causality::Independent,
    ];
    /// The attribute text.
    pub fn text(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::StructuralParameter => "structuralParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

/// `variability`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    /// `constant`.
    Constant,
    /// `fixed`.
    Fixed,
    /// `tunable`.
    Tunable,
    /// `discrete`.
    Discrete,
    /// `continuous` (Float types only).
    Continuous,
}

impl Variability {
    /// Every variability.
    pub const ALL: [Variability; 5] = [
        Variability::Constant,
        Variability::Fixed,
        Variability::Tunable,
        Variability::Discrete,
        Variability::Continuous,
    ];
    /// The attribute text.
    pub fn text(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// `initial`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    /// `exact`: `start` is the value.
    Exact,
    /// `approx`: `start` is a guess for an iteration.
    Approx,
    /// `calculated`: computed from other variables.
    Calculated,
}

impl Initial {
    /// Every value.
    pub const ALL: [Initial; 3] = [Initial::Exact, Initial::Approx, Initial::Calculated];
    /// The attribute text.
    pub fn text(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// A value of `start`, `min`, `max` or `nominal`, in the variable's type: integers exact.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Float32 / Float64 (finite when read).
    Float(f64),
    /// A signed integer or Enumeration value.
    Int(i64),
    /// An unsigned integer value.
    UInt(u64),
    /// A Boolean.
    Bool(bool),
    /// A String.
    Str(String),
    /// A Binary value (the bytes of its hexadecimal text).
    Bytes(Vec<u8>),
}

impl Value {
    /// The value as `f64` (integers rounded to the nearest `f64`, booleans 0 / 1); `None` for text and bytes.
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Float(x) => Some(x),
            Value::Int(x) => Some(x as f64),
            Value::UInt(x) => Some(x as f64),
            Value::Bool(b) => Some(b as u8 as f64),
            Value::Str(_) | Value::Bytes(_) => None,
        }
    }
}

/// A `<Dimension>` of an FMI 3 array variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// `start="n"`: a fixed extent.
    Fixed(u64),
    /// `valueReference="vr"`: the extent is the value of that structural parameter (or constant).
    Parameter(u32),
}

/// One `<Item>` of an Enumeration type.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EnumItem {
    /// `name`.
    pub name: String,
    /// `value`.
    pub value: i64,
    /// `description`.
    pub description: Option<String>,
}

/// The attributes a type definition and a variable share (a variable's own override its `declaredType`'s).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TypeAttrs {
    /// `quantity`.
    pub quantity: Option<String>,
    /// `unit` (Float types).
    pub unit: Option<String>,
    /// `displayUnit` (Float types).
    pub display_unit: Option<String>,
    /// `relativeQuantity`.
    pub relative_quantity: bool,
    /// `unbounded`.
    pub unbounded: bool,
    /// `min`.
    pub min: Option<Value>,
    /// `max`.
    pub max: Option<Value>,
    /// `nominal`.
    pub nominal: Option<Value>,
}

/// A type definition: FMI 2 `<SimpleType name><Real …/></SimpleType>`, FMI 3 `<Float64Type name …/>`.
#[derive(Debug, Clone, PartialEq)]
pub struct TypeDef {
    /// `name`.
    pub name: String,
    /// The type it refines.
    pub ty: VarType,
    /// `description`.
    pub description: Option<String>,
    /// Unit, range, quantity.
    pub attrs: TypeAttrs,
    /// Enumeration items.
    pub items: Vec<EnumItem>,
}

/// One model variable (FMI 2 scalar, FMI 3 scalar or array).
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// `name`.
    pub name: String,
    /// `valueReference`.
    pub value_reference: u32,
    /// Its type.
    pub ty: VarType,
    /// `causality` (absent = `local`).
    pub causality: Causality,
    /// `variability` as written (see [`Variable::variability`] for the default).
    pub variability_attr: Option<Variability>,
    /// `initial`.
    pub initial: Option<Initial>,
    /// `description`.
    pub description: Option<String>,
    /// `declaredType`.
    pub declared_type: Option<String>,
    /// Unit, range, quantity written on the variable (not those of its declared type).
    pub attrs: TypeAttrs,
    /// `start`: one value per element (FMI 3 arrays: a list; empty = no start).
    pub start: Vec<Value>,
    /// FMI 3 `<Dimension>`s (empty = a scalar).
    pub dimensions: Vec<Dimension>,
    /// `derivative`: the variable (FMI 2: by value reference after conversion) this is the derivative of.
    pub derivative: Option<u32>,
    /// `canHandleMultipleSetPerTimeInstant` (FMI 2) / `canHandleMultipleSetPerTimeInstant` (FMI 3).
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    /// FMI 3 `clocks`: value references of the clocks of this variable.
    pub clocks: Vec<u32>,
    /// FMI 3 Clock attributes (Clock variables only).
    pub clock: Option<ClockAttrs>,
    /// Where it is in the document (line, column; 1-based; (0, 0) when built in code).
    pub position: (u32, u32),
}

/// The attributes of an FMI 3 `<Clock>` (FMI 3.0 §2.4.7.6).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ClockAttrs {
    /// `canBeDeactivated`.
    pub can_be_deactivated: bool,
    /// `priority`.
    pub priority: Option<u32>,
    /// `intervalVariability`: `constant`, `fixed`, `tunable`, `changing`, `countdown` or `triggered`.
    pub interval_variability: Option<String>,
    /// `intervalDecimal` \[s\].
    pub interval_decimal: Option<f64>,
    /// `shiftDecimal` \[s\].
    pub shift_decimal: Option<f64>,
    /// `supportsFraction`.
    pub supports_fraction: bool,
    /// `resolution`.
    pub resolution: Option<u64>,
    /// `intervalCounter`.
    pub interval_counter: Option<u64>,
    /// `shiftCounter`.
    pub shift_counter: Option<u64>,
}

impl Variable {
    /// A scalar of `ty` with causality `local` and nothing else given.
    pub fn new(name: impl Into<String>, value_reference: u32, ty: VarType) -> Variable {
        Variable {
            name: name.into(),
            value_reference,
            ty,
            causality: Causality::Local,
            variability_attr: None,
            initial: None,
            description: None,
            declared_type: None,
            attrs: TypeAttrs::default(),
            start: Vec::new(),
            dimensions: Vec::new(),
            derivative: None,
            can_handle_multiple_set_per_time_instant: None,
            clocks: Vec::new(),
            clock: None,
            position: (0, 0),
        }
    }

    /// `variability`, or its default: `continuous` for Float types, `discrete` for the others
    /// (FMI 2 and 3 defaults; a Clock's is `discrete`).
    pub fn variability(&self) -> Variability {
        self.variability_attr.unwrap_or(if self.ty.is_float() {
            Variability::Continuous
        } else {
            Variability::Discrete
        })
    }

    /// Whether it is an array (FMI 3 `<Dimension>`).
    pub fn is_array(&self) -> bool {
        !self.dimensions.is_empty()
    }
}

/// An entry of `ModelStructure` (FMI 2 `<Unknown>`, FMI 3 `<Output>`, `<ContinuousStateDerivative>`, …).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Unknown {
    /// The value reference of the unknown (FMI 2: that of the variable at `index`).
    pub value_reference: u32,
    /// `dependencies` as value references; `None` = the attribute is absent (depends on all knowns).
    pub dependencies: Option<Vec<u32>>,
    /// `dependenciesKind`, one word per dependency.
    pub dependencies_kind: Option<Vec<String>>,
}

/// `ModelStructure`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelStructure {
    /// FMI 2 `Outputs/Unknown`, FMI 3 `Output`.
    pub outputs: Vec<Unknown>,
    /// FMI 2 `Derivatives/Unknown`, FMI 3 `ContinuousStateDerivative`.
    pub derivatives: Vec<Unknown>,
    /// FMI 3 `ClockedState`.
    pub clocked_states: Vec<Unknown>,
    /// FMI 2 `InitialUnknowns/Unknown`, FMI 3 `InitialUnknown`.
    pub initial_unknowns: Vec<Unknown>,
    /// FMI 3 `EventIndicator`.
    pub event_indicators: Vec<Unknown>,
}
