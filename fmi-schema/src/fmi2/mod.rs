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

pub use crate::{Initial, IntegerAttributes, RealAttributes, Variability, VariableNamingConvention};
pub use read::read;
pub use write::write;

use std::fmt;

/// The version string this module reads and writes.
pub const FMI_VERSION: &str = "2.0";

/// `causality` of a variable (FMI 2.0.4 section 2.2.7).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Default)]
pub enum Causality {
    /// `parameter`: set by the environment, constant during the simulation.
    Parameter,
    /// `calculatedParameter`: computed from parameters during initialization.
    CalculatedParameter,
    /// `input`: set by the environment.
    Input,
    /// `output`: computed by the FMU, may be connected.
    Output,
    /// `local` (the default): computed by the FMU, not for connections.
    #[default]
    Local,
    /// `independent`: the independent variable (usually time).
    Independent,
}

impl Causality {
    /// Every causality, in the order of the standard.
    pub const ALL: [Causality; 6] = [
        Causality::Parameter,
        Causality::CalculatedParameter,
        Causality::Input,
        Causality::Output,
        Causality::Local,
        Causality::Independent,
    ];

    /// The XML value.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }

    /// The causality with XML value `s`, if any.
    pub fn from_xml(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.as_str() == s)
    }
}

impl fmt::Display for Causality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.as_str())
    }
}

/// `dependenciesKind` of one dependency in `<ModelStructure>` (FMI 2.0.4 section 2.2.8).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum DependencyKind {
    /// `dependent`: no particular structure.
    Dependent,
    /// `constant`: a constant factor.
    Constant,
    /// `fixed`: a factor fixed after initialization.
    Fixed,
    /// `tunable`: a factor that changes only when tunable parameters change.
    Tunable,
    /// `discrete`: a factor that changes only at events.
    Discrete,
}

impl DependencyKind {
    /// Every kind, in the order of the standard.
    pub const ALL: [DependencyKind; 5] = [
        DependencyKind::Dependent,
        DependencyKind::Constant,
        DependencyKind::Fixed,
        DependencyKind::Tunable,
        DependencyKind::Discrete,
    ];

    /// The XML value.
    pub fn as_str(self) -> &'static str {
        match self {
            DependencyKind::Dependent => "dependent",
            DependencyKind::Constant => "constant",
            DependencyKind::Fixed => "fixed",
            DependencyKind::Tunable => "tunable",
            DependencyKind::Discrete => "discrete",
        }
    }

    /// The kind with XML value `s`, if any.
    pub fn from_xml(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.as_str() == s)
    }
}

impl fmt::Display for DependencyKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.as_str())
    }
}

/// The base type of a variable or simple type.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `Real` (`fmi2Real`, a double).
    Real,
    /// `Integer` (`fmi2Integer`).
    Integer,
    /// `Boolean` (`fmi2Boolean`).
    Boolean,
    /// `String` (`fmi2String`).
    String,
    /// `Enumeration` (accessed as `fmi2Integer`).
    Enumeration,
}

impl VarType {
    /// The element name.
    pub fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }
}

impl fmt::Display for VarType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.as_str())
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
    /// `description`.
    pub description: Option<String>,
    /// `author`.
    pub author: Option<String>,
    /// `version` (of the model).
    pub version: Option<String>,
    /// `copyright`.
    pub copyright: Option<String>,
    /// `license`.
    pub license: Option<String>,
    /// `generationTool`.
    pub generation_tool: Option<String>,
    /// `generationDateAndTime`.
    pub generation_date_and_time: Option<String>,
    /// `variableNamingConvention`.
    pub variable_naming_convention: Option<VariableNamingConvention>,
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

/// `<Unit>` of `<UnitDefinitions>`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Unit {
    /// `name`, e.g. `N.m`.
    pub name: String,
    /// `<BaseUnit>`: the unit in SI base units.
    pub base_unit: Option<BaseUnit>,
    /// `<DisplayUnit>`s.
    pub display_units: Vec<DisplayUnit>,
}

/// `<BaseUnit>`: `factor * (kg^kg m^m s^s A^A K^K mol^mol cd^cd rad^rad) + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseUnit {
    /// Exponent of kg.
    pub kg: i32,
    /// Exponent of m.
    pub m: i32,
    /// Exponent of s.
    pub s: i32,
    /// Exponent of A.
    pub a: i32,
    /// Exponent of K.
    pub k: i32,
    /// Exponent of mol.
    pub mol: i32,
    /// Exponent of cd.
    pub cd: i32,
    /// Exponent of rad.
    pub rad: i32,
    /// `factor` (default 1).
    pub factor: f64,
    /// `offset` (default 0).
    pub offset: f64,
}

impl Default for BaseUnit {
    fn default() -> Self {
        BaseUnit { kg: 0, m: 0, s: 0, a: 0, k: 0, mol: 0, cd: 0, rad: 0, factor: 1.0, offset: 0.0 }
    }
}

impl BaseUnit {
    /// Exponents in the standard's order kg, m, s, A, K, mol, cd, rad.
    pub fn exponents(&self) -> [i32; 8] {
        [self.kg, self.m, self.s, self.a, self.k, self.mol, self.cd, self.rad]
    }

    /// A base unit with these exponents (kg, m, s, A, K, mol, cd, rad), factor 1, offset 0.
    pub fn from_exponents(e: [i32; 8]) -> BaseUnit {
        BaseUnit { kg: e[0], m: e[1], s: e[2], a: e[3], k: e[4], mol: e[5], cd: e[6], rad: e[7], ..BaseUnit::default() }
    }
}

/// `<DisplayUnit>`: `display = factor * unit + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct DisplayUnit {
    /// `name`.
    pub name: String,
    /// `factor` (default 1).
    pub factor: f64,
    /// `offset` (default 0).
    pub offset: f64,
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

/// `<Enumeration>` of a simple type.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct EnumerationType {
    /// `quantity`.
    pub quantity: Option<String>,
    /// `<Item>`s.
    pub items: Vec<Item>,
}

/// `<Item>` of an enumeration type.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// `name`.
    pub name: String,
    /// `value`.
    pub value: i32,
    /// `description`.
    pub description: Option<String>,
}

/// `<Category>` of `<LogCategories>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Category {
    /// `name`, as passed to `fmi2SetDebugLogging`.
    pub name: String,
    /// `description`.
    pub description: Option<String>,
}

/// `<DefaultExperiment>`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct DefaultExperiment {
    /// `startTime` (s).
    pub start_time: Option<f64>,
    /// `stopTime` (s).
    pub stop_time: Option<f64>,
    /// `tolerance` (relative).
    pub tolerance: Option<f64>,
    /// `stepSize` (s).
    pub step_size: Option<f64>,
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
