//! FMI 3.0 `modelDescription.xml` (schema `fmi3ModelDescription.xsd` of the
//! FMI 3.0 standard, section 2.4) as typed data, [`read`] and [`write`](fn@write).
//!
//! The same conventions as [`crate::fmi2`]: optional attributes are `Option`s
//! (a file reads back as written), except `causality` (default `local`),
//! `variability` (default by type: `continuous` for `Float32`/`Float64`,
//! `discrete` otherwise, `fixed` for parameters) and the capability flags
//! (default `false`), which are resolved. The enums FMI 2.0 and 3.0 share
//! ([`Variability`], [`Initial`], [`DependencyKind`]), the attribute group of
//! `Float32`/`Float64` ([`RealAttributes`]) and the unit, log-category and
//! default-experiment elements are the same in both versions (declared once,
//! with their reader and writer, and re-exported by both modules).
//!
//! FMI 3.0 differs from 2.0 where this module's types differ: one element per
//! variable type (`<Float64 .../>`, not `<ScalarVariable><Real/>`), every
//! type from `Float32` to `UInt64`, `Binary` and `Clock`; arrays
//! (`<Dimension>`, and `start` a list); `<ModelStructure>` naming variables by
//! value reference, not by index; `instantiationToken` instead of `guid`; a
//! `structuralParameter` causality; `String` and `Binary` start values as
//! `<Start value=".."/>` children.
//!
//! Not kept: `<ScheduledExecution>`, `<Alias>`, `<Annotations>`, `<ClockedState>`
//! lists, the clock attributes of `<Clock>` variables and
//! types, a display unit's `inverse`, and attributes or elements the standard
//! does not define.

mod read;
mod write;

pub use crate::common::{About, BaseUnit, Category, DefaultExperiment, DependencyKind, DisplayUnit, Unit};
pub use crate::{Initial, RealAttributes, Variability, VariableNamingConvention};
pub use read::read;
pub use write::write;

use crate::common::{interface_attributes, xml_enum};

/// The version string this module writes (it reads any `3.x`).
pub const FMI_VERSION: &str = "3.0";

xml_enum! {
    /// `causality` of a variable (FMI 3.0 section 2.4.7.4).
    #[derive(Default)]
    pub enum Causality {
        /// `structuralParameter`: a parameter that may change the structure (array sizes).
        StructuralParameter = "structuralParameter",
        /// `parameter`: set by the environment, constant during the simulation.
        Parameter = "parameter",
        /// `calculatedParameter`: computed from parameters during initialization.
        CalculatedParameter = "calculatedParameter",
        /// `input`: set by the environment.
        Input = "input",
        /// `output`: computed by the FMU, may be connected.
        Output = "output",
        /// `local` (the default): computed by the FMU, not for connections.
        #[default]
        Local = "local",
        /// `independent`: the independent variable (usually time); exactly one per FMU.
        Independent = "independent",
    }
}

impl Causality {
    /// The FMI 2.0 causality of the same name (`None` for `structuralParameter`, which 2.0 lacks).
    pub fn to_fmi2(self) -> Option<crate::fmi2::Causality> {
        crate::fmi2::Causality::from_xml(self.as_str())
    }

    /// The FMI 3.0 causality of an FMI 2.0 one (every FMI 2.0 causality exists in 3.0).
    pub fn from_fmi2(c: crate::fmi2::Causality) -> Self {
        Causality::from_xml(c.as_str()).unwrap_or_default()
    }
}

xml_enum! {
    /// The type of a variable or type definition: its element name (`Float64`,
    /// `Int32`, ...) and the C type of its `fmi3Get`/`fmi3Set` functions.
    pub enum VarType {
        /// `Float32` (`fmi3Float32`, a float).
        Float32 = "Float32",
        /// `Float64` (`fmi3Float64`, a double).
        Float64 = "Float64",
        /// `Int8`.
        Int8 = "Int8",
        /// `UInt8`.
        UInt8 = "UInt8",
        /// `Int16`.
        Int16 = "Int16",
        /// `UInt16`.
        UInt16 = "UInt16",
        /// `Int32`.
        Int32 = "Int32",
        /// `UInt32`.
        UInt32 = "UInt32",
        /// `Int64`.
        Int64 = "Int64",
        /// `UInt64`.
        UInt64 = "UInt64",
        /// `Boolean` (`fmi3Boolean`, a C `bool`).
        Boolean = "Boolean",
        /// `String` (`fmi3String`).
        String = "String",
        /// `Binary` (`fmi3Binary`, bytes with a length).
        Binary = "Binary",
        /// `Enumeration` (accessed as `fmi3Int64`).
        Enumeration = "Enumeration",
        /// `Clock`.
        Clock = "Clock",
    }
}

impl VarType {
    /// The type whose variable element is named `s`, if any.
    pub fn from_element(s: &str) -> Option<Self> {
        Self::from_xml(s)
    }

    /// Whether this is `Float32` or `Float64` (the types that may be continuous).
    pub fn is_float(self) -> bool {
        matches!(self, VarType::Float32 | VarType::Float64)
    }

    /// The range of an integer type (`Int8` .. `UInt64`; `Enumeration` as `Int64`), `None` for the others.
    pub fn integer_range(self) -> Option<(i128, i128)> {
        Some(match self {
            VarType::Int8 => (i8::MIN.into(), i8::MAX.into()),
            VarType::UInt8 => (0, u8::MAX.into()),
            VarType::Int16 => (i16::MIN.into(), i16::MAX.into()),
            VarType::UInt16 => (0, u16::MAX.into()),
            VarType::Int32 => (i32::MIN.into(), i32::MAX.into()),
            VarType::UInt32 => (0, u32::MAX.into()),
            VarType::Int64 | VarType::Enumeration => (i64::MIN.into(), i64::MAX.into()),
            VarType::UInt64 => (0, u64::MAX.into()),
            _ => return None,
        })
    }
}

/// `<fmiModelDescription>`: the whole file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ModelDescription {
    /// `fmiVersion` (`3.0`).
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `instantiationToken`: must match the one passed to `fmi3InstantiateCoSimulation`.
    pub instantiation_token: String,
    /// `description`, `author`, `version`, `copyright`, `license`,
    /// `generationTool`, `generationDateAndTime`, `variableNamingConvention`.
    pub about: About,
    /// `<CoSimulation>`, when the FMU supports co-simulation.
    pub co_simulation: Option<CoSimulation>,
    /// `<ModelExchange>`, when the FMU supports model exchange.
    pub model_exchange: Option<ModelExchange>,
    /// `<UnitDefinitions>`.
    pub unit_definitions: Vec<Unit>,
    /// `<TypeDefinitions>`.
    pub type_definitions: Vec<TypeDefinition>,
    /// `<LogCategories>`.
    pub log_categories: Vec<Category>,
    /// `<DefaultExperiment>`.
    pub default_experiment: Option<DefaultExperiment>,
    /// `<ModelVariables>`, in file order.
    pub model_variables: Vec<Variable>,
    /// `<ModelStructure>`.
    pub model_structure: ModelStructure,
}

impl ModelDescription {
    /// The variable named `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.model_variables.iter().find(|v| v.name == name)
    }

    /// The variable with value reference `vr` (FMI 3.0 value references are unique).
    pub fn by_value_reference(&self, vr: u32) -> Option<&Variable> {
        self.model_variables.iter().find(|v| v.value_reference == vr)
    }

    /// The type definition named `name`.
    pub fn type_definition(&self, name: &str) -> Option<&TypeDefinition> {
        self.type_definitions.iter().find(|t| t.name == name)
    }

    /// The unit of a float variable: its own `unit`, else that of its declared type.
    pub fn unit_of<'a>(&'a self, v: &'a Variable) -> Option<&'a str> {
        let VariableKind::Float(f) = &v.kind else { return None };
        f.attributes.unit.as_deref().or_else(|| match &self.type_definition(v.declared_type.as_deref()?)?.kind {
            TypeDefinitionKind::Float(r) => r.unit.as_deref(),
            _ => None,
        })
    }
}

/// `<CoSimulation>`: the co-simulation interface and its capability flags (all default `false`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CoSimulation {
    /// `modelIdentifier`: the shared library's file stem (FMI 3.0 function names carry no prefix).
    pub model_identifier: String,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canGetAndSetFMUState`.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUState`.
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivatives`.
    pub provides_directional_derivatives: bool,
    /// `providesAdjointDerivatives`.
    pub provides_adjoint_derivatives: bool,
    /// `providesPerElementDependencies`.
    pub provides_per_element_dependencies: bool,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_communication_step_size: bool,
    /// `fixedInternalStepSize` (s).
    pub fixed_internal_step_size: Option<f64>,
    /// `maxOutputDerivativeOrder` (default 0).
    pub max_output_derivative_order: u32,
    /// `recommendedIntermediateInputSmoothness` (default 0).
    pub recommended_intermediate_input_smoothness: i32,
    /// `providesIntermediateUpdate`.
    pub provides_intermediate_update: bool,
    /// `mightReturnEarlyFromDoStep`.
    pub might_return_early_from_do_step: bool,
    /// `canReturnEarlyAfterIntermediateUpdate`.
    pub can_return_early_after_intermediate_update: bool,
    /// `hasEventMode`.
    pub has_event_mode: bool,
    /// `providesEvaluateDiscreteStates`.
    pub provides_evaluate_discrete_states: bool,
}

interface_attributes! {
    CoSimulation {
        model_identifier: required "modelIdentifier",
        needs_execution_tool: flag "needsExecutionTool",
        can_be_instantiated_only_once_per_process: flag "canBeInstantiatedOnlyOncePerProcess",
        can_get_and_set_fmu_state: flag "canGetAndSetFMUState",
        can_serialize_fmu_state: flag "canSerializeFMUState",
        provides_directional_derivatives: flag "providesDirectionalDerivatives",
        provides_adjoint_derivatives: flag "providesAdjointDerivatives",
        provides_per_element_dependencies: flag "providesPerElementDependencies",
        can_handle_variable_communication_step_size: flag "canHandleVariableCommunicationStepSize",
        fixed_internal_step_size: double "fixedInternalStepSize",
        max_output_derivative_order: uint "maxOutputDerivativeOrder",
        recommended_intermediate_input_smoothness: int "recommendedIntermediateInputSmoothness",
        provides_intermediate_update: flag "providesIntermediateUpdate",
        might_return_early_from_do_step: flag "mightReturnEarlyFromDoStep",
        can_return_early_after_intermediate_update: flag "canReturnEarlyAfterIntermediateUpdate",
        has_event_mode: flag "hasEventMode",
        provides_evaluate_discrete_states: flag "providesEvaluateDiscreteStates",
    }
}

/// `<ModelExchange>`: the model-exchange interface and its capability flags (all default `false`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ModelExchange {
    /// `modelIdentifier`: the shared library's file stem.
    pub model_identifier: String,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canGetAndSetFMUState`.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUState`.
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivatives`.
    pub provides_directional_derivatives: bool,
    /// `providesAdjointDerivatives`.
    pub provides_adjoint_derivatives: bool,
    /// `providesPerElementDependencies`.
    pub provides_per_element_dependencies: bool,
    /// `needsCompletedIntegratorStep`.
    pub needs_completed_integrator_step: bool,
    /// `providesEvaluateDiscreteStates`.
    pub provides_evaluate_discrete_states: bool,
}

interface_attributes! {
    ModelExchange {
        model_identifier: required "modelIdentifier",
        needs_execution_tool: flag "needsExecutionTool",
        can_be_instantiated_only_once_per_process: flag "canBeInstantiatedOnlyOncePerProcess",
        can_get_and_set_fmu_state: flag "canGetAndSetFMUState",
        can_serialize_fmu_state: flag "canSerializeFMUState",
        provides_directional_derivatives: flag "providesDirectionalDerivatives",
        provides_adjoint_derivatives: flag "providesAdjointDerivatives",
        provides_per_element_dependencies: flag "providesPerElementDependencies",
        needs_completed_integrator_step: flag "needsCompletedIntegratorStep",
        provides_evaluate_discrete_states: flag "providesEvaluateDiscreteStates",
    }
}

/// A type definition of `<TypeDefinitions>` (`<Float64Type>`, `<EnumerationType>`, ...).
#[derive(Clone, Debug, PartialEq)]
pub struct TypeDefinition {
    /// `name`, referred to by `declaredType`.
    pub name: String,
    /// `description`.
    pub description: Option<String>,
    /// The element's type (`Float64` for `<Float64Type>`).
    pub var_type: VarType,
    /// The attributes of that type.
    pub kind: TypeDefinitionKind,
}

/// What a type definition says beyond its name, by type.
#[derive(Clone, Debug, PartialEq)]
pub enum TypeDefinitionKind {
    /// `<Float32Type>`, `<Float64Type>`.
    Float(RealAttributes),
    /// `<Int8Type>` .. `<UInt64Type>`.
    Integer(IntegerAttributes),
    /// `<BooleanType>`, `<StringType>`, `<ClockType>` (clock attributes not kept).
    Plain,
    /// `<BinaryType>`.
    Binary(BinaryAttributes),
    /// `<EnumerationType>` with its items.
    Enumeration(EnumerationType),
}

/// `quantity`, `min` and `max` of an integer type or variable, in a range
/// that holds every integer type (`min`/`max` are checked against the type's own range).
pub type IntegerAttributes = crate::attributes::IntegerAttributes<i128>;

/// `mimeType` and `maxSize` of a `Binary` type or variable.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BinaryAttributes {
    /// `mimeType` (default `application/octet-stream`).
    pub mime_type: Option<String>,
    /// `maxSize` (bytes).
    pub max_size: Option<u64>,
}

/// `<EnumerationType>`, its items' values `xs:long`.
pub type EnumerationType = crate::common::EnumerationType<i64>;

/// `<Item>` of an enumeration type (`value` an `xs:long`).
pub type Item = crate::common::Item<i64>;

/// `<Dimension>` of an array variable: a fixed size, or the value reference of
/// the (structural parameter or constant) variable that holds it.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Dimension {
    /// `start`: the fixed size.
    pub start: Option<u64>,
    /// `valueReference`: the variable holding the size.
    pub value_reference: Option<u32>,
}

/// A variable of `<ModelVariables>`: `<Float64>`, `<Int32>`, `<String>`, ...
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// `name`.
    pub name: String,
    /// `valueReference` (unique in the file).
    pub value_reference: u32,
    /// `description`.
    pub description: Option<String>,
    /// `causality` (absent = `local`).
    pub causality: Causality,
    /// `variability` (absent = the default of the type and causality).
    pub variability: Variability,
    /// `initial`, as written (see [`Variable::initial_or_default`]).
    pub initial: Option<Initial>,
    /// `canHandleMultipleSetPerTimeInstant`.
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    /// `intermediateUpdate`.
    pub intermediate_update: Option<bool>,
    /// `previous`: the value reference of the variable this is the previous value of.
    pub previous: Option<u32>,
    /// `declaredType`: a [`TypeDefinition`] name (required for enumerations).
    pub declared_type: Option<String>,
    /// `clocks`: the value references of the clocks this variable belongs to.
    pub clocks: Option<Vec<u32>>,
    /// `<Dimension>`s: empty for a scalar.
    pub dimensions: Vec<Dimension>,
    /// The element's type.
    pub var_type: VarType,
    /// The type's attributes and the start value.
    pub kind: VariableKind,
}

impl Variable {
    /// Whether the variable has a start value.
    pub fn has_start(&self) -> bool {
        match &self.kind {
            VariableKind::Float(f) => f.start.is_some(),
            VariableKind::Integer(i) | VariableKind::Enumeration(i) => i.start.is_some(),
            VariableKind::Boolean(b) => b.is_some(),
            VariableKind::String(s) | VariableKind::Binary(s, _) => !s.is_empty(),
            VariableKind::Clock => false,
        }
    }

    /// `initial`, or its default when absent (FMI 3.0 section 2.4.7.5, the
    /// table of `initial`): `exact` for parameters, inputs and constants,
    /// `calculated` for calculated parameters and other outputs and locals,
    /// none for the independent variable.
    pub fn initial_or_default(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        match (self.causality, self.variability) {
            (Causality::Independent, _) => None,
            (Causality::StructuralParameter | Causality::Parameter | Causality::Input, _) => Some(Initial::Exact),
            (_, Variability::Constant) => Some(Initial::Exact),
            _ => Some(Initial::Calculated),
        }
    }
}

/// A variable's type attributes and start value, by type.
#[derive(Clone, Debug, PartialEq)]
pub enum VariableKind {
    /// `Float32`, `Float64`.
    Float(FloatVariable),
    /// `Int8` .. `UInt64`.
    Integer(IntegerVariable),
    /// `Boolean`: its start values (`None`: no `start`).
    Boolean(Option<Vec<bool>>),
    /// `String`: one `<Start value>` per element (empty: none).
    String(Vec<String>),
    /// `Binary`: one `<Start value>` per element, as the hex text of the file, and the type's attributes.
    Binary(Vec<String>, BinaryAttributes),
    /// `Enumeration`: as an `Int64`.
    Enumeration(IntegerVariable),
    /// `Clock` (its attributes are not kept).
    Clock,
}

/// `Float32`/`Float64` attributes of a variable.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct FloatVariable {
    /// `quantity`, `unit`, `min`, `max`, ... (the group a float type definition has too).
    pub attributes: RealAttributes,
    /// `start`: one value per element (`Float32` values are exact as `f64`).
    pub start: Option<Vec<f64>>,
    /// `derivative`: the value reference of the variable this is the derivative of.
    pub derivative: Option<u32>,
    /// `reinit`.
    pub reinit: Option<bool>,
}

/// Attributes of an integer or enumeration variable.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct IntegerVariable {
    /// `quantity`, `min`, `max`.
    pub attributes: IntegerAttributes,
    /// `start`: one value per element, each in the type's range.
    pub start: Option<Vec<i128>>,
}

/// `<ModelStructure>` (FMI 3.0 section 2.4.8): unknowns by value reference.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ModelStructure {
    /// `<Output>`: every output, with its direct dependencies.
    pub outputs: Vec<Unknown>,
    /// `<ContinuousStateDerivative>`.
    pub continuous_state_derivatives: Vec<Unknown>,
    /// `<InitialUnknown>`: what is computed during initialization, with its dependencies.
    pub initial_unknowns: Vec<Unknown>,
    /// `<EventIndicator>`: the event indicators of model exchange, in `fmi3GetEventIndicators` order.
    pub event_indicators: Vec<Unknown>,
}

/// An unknown of `<ModelStructure>`: a variable by value reference and what it depends on.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Unknown {
    /// `valueReference`.
    pub value_reference: u32,
    /// `dependencies` (value references): `None` = absent (may depend on
    /// everything), `Some(vec![])` = written empty (depends on nothing).
    pub dependencies: Option<Vec<u32>>,
    /// `dependenciesKind`, one per dependency.
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}
