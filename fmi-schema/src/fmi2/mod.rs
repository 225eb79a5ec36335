//! FMI 2.0 `modelDescription.xml` (schema `fmi2ModelDescription.xsd` of the
//! FMI 2.0.4 standard, section 2.2) as typed data, [`read`] and [`write`](fn@write).
//!
//! The types keep what the file says: optional attributes are `Option`s
//! (`None` = absent, so a file reads back as written), except where the
//! standard gives a default that the master and the exporter rely on:
//! `causality` (default `local`), `variability` (default `continuous`) and the
//! capability flags (default `false`) are resolved. `initial` stays as
//! written; [`ScalarVariable::initial_or_default`] applies the standard's table.
//!
//! Not kept: `<VendorAnnotations>`, `<Annotations>` and attributes or elements
//! the standard does not define (vendors add many; they are skipped, not refused).

pub(crate) mod read;
pub(crate) mod write;

pub use crate::common::{About, BaseUnit, Category, DefaultExperiment, DependencyKind, DisplayUnit, EnumerationType, Item, Unit};
pub use crate::{Initial, IntegerAttributes, RealAttributes, Variability, VariableNamingConvention};
pub use read::read;
pub use write::write;

use crate::common::{interface_attributes, xml_enum};

/// The version string this module reads and writes.
pub const FMI_VERSION: &str = "2.0";

xml_enum! {
    /// `causality` of a variable (FMI 2.0.4 section 2.2.7).
    #[derive(Default)]
    pub enum Causality {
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
        /// `independent`: the independent variable (usually time).
        Independent = "independent",
    }
}

xml_enum! {
    /// The base type of a variable or simple type: its type element's name.
    pub enum VarType {
        /// `Real` (`fmi2Real`, a double).
        Real = "Real",
        /// `Integer` (`fmi2Integer`).
        Integer = "Integer",
        /// `Boolean` (`fmi2Boolean`).
        Boolean = "Boolean",
        /// `String` (`fmi2String`).
        String = "String",
        /// `Enumeration` (accessed as `fmi2Integer`).
        Enumeration = "Enumeration",
    }
}

/// `<fmiModelDescription>`: the whole file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ModelDescription {
    /// `fmiVersion` (`2.0`).
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid`: must match the `fmuGUID` passed to `fmi2Instantiate`.
    pub guid: String,
    /// `description`, `author`, `version`, `copyright`, `license`,
    /// `generationTool`, `generationDateAndTime`, `variableNamingConvention`.
    pub about: About,
    /// `numberOfEventIndicators`.
    pub number_of_event_indicators: Option<u32>,
    /// `<ModelExchange>`, when the FMU supports model exchange.
    pub model_exchange: Option<ModelExchange>,
    /// `<CoSimulation>`, when the FMU supports co-simulation.
    pub co_simulation: Option<CoSimulation>,
    /// `<UnitDefinitions>`.
    pub unit_definitions: Vec<Unit>,
    /// `<TypeDefinitions>`.
    pub type_definitions: Vec<SimpleType>,
    /// `<LogCategories>`.
    pub log_categories: Vec<Category>,
    /// `<DefaultExperiment>`.
    pub default_experiment: Option<DefaultExperiment>,
    /// `<ModelVariables>`, in file order (the 1-based indices of [`Unknown`] count these).
    pub model_variables: Vec<ScalarVariable>,
    /// `<ModelStructure>`.
    pub model_structure: ModelStructure,
}

impl ModelDescription {
    /// The variable named `name`.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.model_variables.iter().find(|v| v.name == name)
    }

    /// The simple type named `name`.
    pub fn simple_type(&self, name: &str) -> Option<&SimpleType> {
        self.type_definitions.iter().find(|t| t.name == name)
    }

    /// The variable an [`Unknown`] (or a dependency) index refers to (1-based).
    pub fn by_index(&self, index: u32) -> Option<&ScalarVariable> {
        (index as usize).checked_sub(1).and_then(|i| self.model_variables.get(i))
    }

    /// The unit of a Real variable: its own `unit`, else that of its declared type.
    pub fn unit_of<'a>(&'a self, v: &'a ScalarVariable) -> Option<&'a str> {
        let VariableKind::Real(r) = &v.kind else { return None };
        r.attributes.unit.as_deref().or_else(|| {
            let t = self.simple_type(r.declared_type.as_deref()?)?;
            match &t.kind {
                SimpleTypeKind::Real(rt) => rt.unit.as_deref(),
                _ => None,
            }
        })
    }
}

/// `<CoSimulation>`: the co-simulation interface and its capability flags (all default `false`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CoSimulation {
    /// `modelIdentifier`: the shared library's file stem and the function prefix.
    pub model_identifier: String,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_communication_step_size: bool,
    /// `canInterpolateInputs`.
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder` (default 0).
    pub max_output_derivative_order: u32,
    /// `canRunAsynchronuously` (sic, the standard's spelling).
    pub can_run_asynchronuously: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`.
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    pub provides_directional_derivative: bool,
    /// `<SourceFiles>`: the `name` of each `<File>`.
    pub source_files: Vec<String>,
}

/// `<ModelExchange>`: the model-exchange interface and its capability flags (all default `false`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ModelExchange {
    /// `modelIdentifier`.
    pub model_identifier: String,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
    /// `completedIntegratorStepNotNeeded`.
    pub completed_integrator_step_not_needed: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`.
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    pub provides_directional_derivative: bool,
    /// `<SourceFiles>`: the `name` of each `<File>`.
    pub source_files: Vec<String>,
}

interface_attributes! {
    CoSimulation {
        model_identifier: required "modelIdentifier",
        needs_execution_tool: flag "needsExecutionTool",
        can_handle_variable_communication_step_size: flag "canHandleVariableCommunicationStepSize",
        can_interpolate_inputs: flag "canInterpolateInputs",
        max_output_derivative_order: uint "maxOutputDerivativeOrder",
        can_run_asynchronuously: flag "canRunAsynchronuously",
        can_be_instantiated_only_once_per_process: flag "canBeInstantiatedOnlyOncePerProcess",
        can_not_use_memory_management_functions: flag "canNotUseMemoryManagementFunctions",
        can_get_and_set_fmu_state: flag "canGetAndSetFMUstate",
        can_serialize_fmu_state: flag "canSerializeFMUstate",
        provides_directional_derivative: flag "providesDirectionalDerivative",
    }
}

interface_attributes! {
    ModelExchange {
        model_identifier: required "modelIdentifier",
        needs_execution_tool: flag "needsExecutionTool",
        completed_integrator_step_not_needed: flag "completedIntegratorStepNotNeeded",
        can_be_instantiated_only_once_per_process: flag "canBeInstantiatedOnlyOncePerProcess",
        can_not_use_memory_management_functions: flag "canNotUseMemoryManagementFunctions",
        can_get_and_set_fmu_state: flag "canGetAndSetFMUstate",
        can_serialize_fmu_state: flag "canSerializeFMUstate",
        provides_directional_derivative: flag "providesDirectionalDerivative",
    }
}

/// `<SimpleType>` of `<TypeDefinitions>`.
#[derive(Clone, Debug, PartialEq)]
pub struct SimpleType {
    /// `name`, referred to by `declaredType`.
    pub name: String,
    /// `description`.
    pub description: Option<String>,
    /// The type element and its attributes.
    pub kind: SimpleTypeKind,
}

/// The type element of a `<SimpleType>`.
#[derive(Clone, Debug, PartialEq)]
pub enum SimpleTypeKind {
    /// `<Real>`.
    Real(RealAttributes),
    /// `<Integer>`.
    Integer(IntegerAttributes),
    /// `<Boolean/>`.
    Boolean,
    /// `<String/>`.
    String,
    /// `<Enumeration>` with its items.
    Enumeration(EnumerationType),
}

impl SimpleTypeKind {
    /// The base type.
    pub fn var_type(&self) -> VarType {
        match self {
            SimpleTypeKind::Real(_) => VarType::Real,
            SimpleTypeKind::Integer(_) => VarType::Integer,
            SimpleTypeKind::Boolean => VarType::Boolean,
            SimpleTypeKind::String => VarType::String,
            SimpleTypeKind::Enumeration(_) => VarType::Enumeration,
        }
    }
}

/// `<ScalarVariable>`.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    /// `name`.
    pub name: String,
    /// `valueReference`.
    pub value_reference: u32,
    /// `description`.
    pub description: Option<String>,
    /// `causality` (absent = `local`).
    pub causality: Causality,
    /// `variability` (absent = `continuous`).
    pub variability: Variability,
    /// `initial`, as written (see [`ScalarVariable::initial_or_default`]).
    pub initial: Option<Initial>,
    /// `canHandleMultipleSetPerTimeInstant`.
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    /// The type element and its attributes.
    pub kind: VariableKind,
}

impl ScalarVariable {
    /// The base type.
    pub fn var_type(&self) -> VarType {
        match &self.kind {
            VariableKind::Real(_) => VarType::Real,
            VariableKind::Integer(_) => VarType::Integer,
            VariableKind::Boolean(_) => VarType::Boolean,
            VariableKind::String(_) => VarType::String,
            VariableKind::Enumeration(_) => VarType::Enumeration,
        }
    }

    /// Whether the type element has a `start` attribute.
    pub fn has_start(&self) -> bool {
        match &self.kind {
            VariableKind::Real(r) => r.start.is_some(),
            VariableKind::Integer(i) => i.start.is_some(),
            VariableKind::Boolean(b) => b.start.is_some(),
            VariableKind::String(s) => s.start.is_some(),
            VariableKind::Enumeration(e) => e.start.is_some(),
        }
    }

    /// `initial`, or its default when absent (FMI 2.0.4 section 2.2.7, the
    /// table after the definition of `initial`): `exact` for parameters and
    /// constant outputs/locals, `calculated` for calculated parameters and other
    /// outputs/locals, none for inputs and the independent variable.
    pub fn initial_or_default(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        match (self.causality, self.variability) {
            (Causality::Input | Causality::Independent, _) => None,
            (Causality::Parameter, _) => Some(Initial::Exact),
            (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
            (Causality::Output | Causality::Local, Variability::Constant) => Some(Initial::Exact),
            (Causality::Output | Causality::Local, _) => Some(Initial::Calculated),
        }
    }
}

/// The type element of a `<ScalarVariable>` with its attributes.
#[derive(Clone, Debug, PartialEq)]
pub enum VariableKind {
    /// `<Real>`.
    Real(RealVariable),
    /// `<Integer>`.
    Integer(IntegerVariable),
    /// `<Boolean>`.
    Boolean(BooleanVariable),
    /// `<String>`.
    String(StringVariable),
    /// `<Enumeration>`.
    Enumeration(EnumerationVariable),
}

/// `<Real>` of a variable.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RealVariable {
    /// `declaredType`: a [`SimpleType`] name.
    pub declared_type: Option<String>,
    /// `quantity`, `unit`, `min`, `max`, ... (the group a `<Real>` simple type has too).
    pub attributes: RealAttributes,
    /// `start`.
    pub start: Option<f64>,
    /// `derivative`: 1-based index of the variable this is the derivative of.
    pub derivative: Option<u32>,
    /// `reinit`.
    pub reinit: Option<bool>,
}

/// `<Integer>` of a variable.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct IntegerVariable {
    /// `declaredType`.
    pub declared_type: Option<String>,
    /// `quantity`, `min`, `max`.
    pub attributes: IntegerAttributes,
    /// `start`.
    pub start: Option<i32>,
}

/// `<Boolean>` of a variable.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BooleanVariable {
    /// `declaredType`.
    pub declared_type: Option<String>,
    /// `start`.
    pub start: Option<bool>,
}

/// `<String>` of a variable.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct StringVariable {
    /// `declaredType`.
    pub declared_type: Option<String>,
    /// `start`.
    pub start: Option<String>,
}

/// `<Enumeration>` of a variable.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct EnumerationVariable {
    /// `declaredType` (required): the enumeration [`SimpleType`].
    pub declared_type: String,
    /// `quantity`, `min`, `max` (as on an `<Integer>`).
    pub attributes: IntegerAttributes,
    /// `start`.
    pub start: Option<i32>,
}

/// `<ModelStructure>` (FMI 2.0.4 section 2.2.8). An absent list and an absent
/// element are the same: no unknowns of that kind.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ModelStructure {
    /// `<Outputs>`: every output, with its direct dependencies.
    pub outputs: Vec<Unknown>,
    /// `<Derivatives>`: the state derivatives.
    pub derivatives: Vec<Unknown>,
    /// `<InitialUnknowns>`: what is computed during initialization, with its dependencies.
    pub initial_unknowns: Vec<Unknown>,
}

/// `<Unknown>`: a variable (1-based `index` into `ModelVariables`) and what it depends on.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Unknown {
    /// `index` (1-based).
    pub index: u32,
    /// `dependencies` (1-based indices): `None` = absent (may depend on
    /// everything), `Some(vec![])` = written empty (depends on nothing).
    pub dependencies: Option<Vec<u32>>,
    /// `dependenciesKind`, one per dependency.
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}
