//! The master's view of a `modelDescription.xml`: read with
//! [`fmi_schema::fmi2`] or [`fmi_schema::fmi3`] (the one model-description
//! code, shared with the export side), checked for what the master needs
//! (FMI 2.0 or 3.0; co-simulation, or FMI 2.0 model exchange, which the master
//! wraps with its own integrator: [`ModelExchangeInfo`]), and flattened into [`Variable`]s with
//! their unit (own or declared type), typed start value and direct output
//! dependencies.
//!
//! The master's own types: [`Type`], every FMI 3.0 type, with FMI 2.0's
//! mapped into it ([`Variable::ty`]: `Real` is `Float64`, `Integer` `Int32`),
//! and [`VarType`], the carrier a variable's values travel in: `Float64` and
//! `Float32` are `Real` (`f64`), `Int8`..`UInt16` and `Int32` are `Integer`
//! (`i32`), `Int64` and `UInt32` are `Int64` (`i64`), `UInt64` is `UInt64`,
//! `Binary` is `Binary` (bytes), an `Enumeration` (an `Int64` in FMI 3.0) is an
//! `Enumeration` (`i32`) when its items and start fit an `i32`, else
//! `Int64` (its items are kept exactly either way, [`Variable::items`]); each variable keeps its FMI 3.0
//! type ([`Variable::fmi3_type`]) for the typed `fmi3Get`/`fmi3Set` calls.
//! Start values are exact in their carrier ([`StartValue`]). An array
//! (`<Dimension>`s) is flattened into
//! one scalar [`Variable`] per element, named `y[1]`, `A[2,3]` (1-based,
//! row-major: the order of FMI 3.0's serialization, section 2.2.4), each with
//! the array's own value reference and its place in the array
//! ([`Variable::element`]; its [`VarRef`] is the pair, so the master never
//! invents a value reference; the FMI 3.0 backend turns element accesses into
//! whole-array calls); [`ModelDescription::arrays`] keeps the shapes for
//! whole-array connections. Structural parameters are fixed at their start
//! values (no configuration mode): they size the arrays and are left out of the
//! view ([`ModelDescription::left_out`] says why a name is missing). An
//! `<Alias>` ([`super::alias`]) is a variable of its own name: the value
//! reference, type and causality of the variable it names, its own
//! description and `displayUnit`. Refused at load, naming the variable:
//! clocks, String and Binary arrays.
//!
//! Architecture invariant: no `unsafe`, no I/O besides the string it is given,
//! no XML here (that is fmi-schema's). Unknown elements and attributes are
//! ignored (vendors add many); what the master relies on is refused with a
//! message naming the cause.

use fmi_schema::fmi2::{self, VariableKind};
use fmi_schema::fmi3;
pub use fmi_schema::fmi2::{Causality, CoSimulation, Variability};
/// A variable's exact type: every FMI 3.0 type (`Float32` .. `UInt64`,
/// `Boolean`, `String`, `Binary`, `Enumeration`; `Clock` is refused at load),
/// FMI 2.0's mapped into it ([`Variable::ty`]: `Real` is `Float64`, `Integer`
/// `Int32`, `Enumeration` `Enumeration`).
pub use fmi_schema::fmi3::VarType as Type;

/// How the master carries a variable's values between units, in the history and
/// into `results.csv`: FMI 2.0's base types, and for the FMI 3.0 types an
/// `f64` or `i32` cannot hold exactly, 64-bit integers and bytes. Which
/// carrier serves an FMI 3.0 type: `Float64`, `Float32` are `Real` (`f64`);
/// `Int8` .. `UInt16`, `Int32` are `Integer` (`i32`); `UInt32` and `Int64` are
/// `Int64` (`i64`, exact for both); `UInt64` is `UInt64`; `Binary` is `Binary`
/// (bytes); an `Enumeration` whose items fit an `i32` is `Enumeration`, one
/// with an item beyond is `Int64`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `f64`: FMI 2.0 `Real`, FMI 3.0 `Float64` and `Float32`.
    Real,
    /// `i32`: FMI 2.0 `Integer`, FMI 3.0 `Int8` .. `Int32`.
    Integer,
    /// `i64`: FMI 3.0 `Int64`, `UInt32`, and an `Enumeration` with an item beyond `i32`.
    Int64,
    /// `u64`: FMI 3.0 `UInt64`.
    UInt64,
    /// `bool`.
    Boolean,
    /// Text.
    String,
    /// Bytes: FMI 3.0 `Binary` (recorded as hex).
    Binary,
    /// An `i32` item of an enumeration type.
    Enumeration,
}

impl VarType {
    /// The name used in messages and `summary.json`: FMI 2.0's for its types.
    pub fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Int64 => "Int64",
            VarType::UInt64 => "UInt64",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Binary => "Binary",
            VarType::Enumeration => "Enumeration",
        }
    }

    /// The carrier of an FMI 2.0 base type.
    pub fn of_fmi2(t: fmi2::VarType) -> VarType {
        match t {
            fmi2::VarType::Real => VarType::Real,
            fmi2::VarType::Integer => VarType::Integer,
            fmi2::VarType::Boolean => VarType::Boolean,
            fmi2::VarType::String => VarType::String,
            fmi2::VarType::Enumeration => VarType::Enumeration,
        }
    }

    /// Whether the values are kept exactly beside their `f64` (64-bit integers,
    /// Strings, bytes), not by the `f64` alone.
    pub fn beside_f64(self) -> bool {
        matches!(self, VarType::Int64 | VarType::UInt64 | VarType::String | VarType::Binary)
    }
}

impl std::fmt::Display for VarType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

/// A parsed start value.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum StartValue {
    /// A `Real` start value.
    Real(f64),
    /// An `Integer` (or `Enumeration`) start value.
    Integer(i32),
    /// An `Int64` (or `UInt32`) start value.
    Int64(i64),
    /// A `UInt64` start value.
    UInt64(u64),
    /// A `Boolean` start value.
    Boolean(bool),
    /// A `String` start value.
    String(String),
    /// A `Binary` start value.
    Binary(Vec<u8>),
}

impl std::fmt::Display for StartValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StartValue::Real(x) => write!(f, "{x}"),
            StartValue::Integer(x) => write!(f, "{x}"),
            StartValue::Int64(x) => write!(f, "{x}"),
            StartValue::UInt64(x) => write!(f, "{x}"),
            StartValue::Boolean(x) => write!(f, "{x}"),
            StartValue::String(x) => write!(f, "{x:?}"),
            StartValue::Binary(b) => f.write_str(&hex(b)),
        }
    }
}

/// Bytes as lower-case hex, two digits a byte (how `results.csv` and
/// `cosim inspect` write a `Binary`, and how FMI 3.0 writes its start values).
pub fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write as _;
    let mut s = String::with_capacity(2 * bytes.len());
    for b in bytes {
        let _ = write!(s, "{b:02x}");
    }
    s
}

/// Hex text (two digits a byte, either case; an optional `0x`; white space
/// between bytes ignored) as bytes; `None` if it is no such text.
pub fn unhex(text: &str) -> Option<Vec<u8>> {
    let t = text.trim();
    let t = t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")).unwrap_or(t);
    let digits: Vec<u8> = t.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    if !digits.len().is_multiple_of(2) {
        return None;
    }
    digits
        .chunks(2)
        .map(|p| u8::from_str_radix(std::str::from_utf8(p).ok()?, 16).ok())
        .collect()
}

/// How the master names a variable to its unit: the FMU's own value
/// reference and, for an element of an FMI 3.0 array, the element's row-major
/// offset (0-based, the order of FMI 3.0's serialization, section 2.2.4) in
/// the array whose value reference `vr` is. Together with the variable's type
/// ([`VarType`]: FMI 2.0 value references are per type) it is a variable's
/// identity in the master, in every backend and in the host protocol; no
/// number here is one the FMU did not declare.
///
/// Shown as `vr 7` for a scalar and `vr 7 [2]` for an element (its offset).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub struct VarRef {
    /// The FMU's value reference (of the array, for an element).
    pub vr: u32,
    /// For an element of an array: its row-major offset in the array.
    pub element: Option<u32>,
}

impl VarRef {
    /// A scalar variable's reference (FMI 2.0's only kind).
    pub const fn scalar(vr: u32) -> VarRef {
        VarRef { vr, element: None }
    }
}

impl From<u32> for VarRef {
    fn from(vr: u32) -> VarRef {
        VarRef::scalar(vr)
    }
}

impl std::fmt::Display for VarRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.element {
            None => write!(f, "vr {}", self.vr),
            Some(k) => write!(f, "vr {} [{k}]", self.vr),
        }
    }
}

/// One `ScalarVariable`, as the master uses it.
#[derive(Clone, Debug)]
pub struct Variable {
    /// Variable name.
    pub name: String,
    /// The FMU's value reference (for an element of an FMI 3.0 array: the
    /// array's; the element is [`Variable::element`], the pair [`Variable::var_ref`]).
    pub vr: u32,
    /// FMI causality (parameter, input, output, ...).
    pub causality: Causality,
    /// FMI variability (constant, fixed, tunable, discrete, continuous).
    pub variability: Variability,
    /// How the master carries its values (the FMI 2.0 base type, or the
    /// carrier of its FMI 3.0 type; the exact type: [`Variable::ty`]).
    pub var_type: VarType,
    /// Start value, when the description gives one.
    pub start: Option<StartValue>,
    /// The variable's `unit`, else that of its declared type (Real only).
    pub unit: Option<String>,
    /// `declaredType` (for an Enumeration: its type, whose items are `items`).
    pub declared_type: Option<String>,
    /// `min` and `max` of a Real, Integer or Enumeration variable: its own,
    /// else those of its declared type.
    pub min: Option<f64>,
    /// See `min`.
    pub max: Option<f64>,
    /// An Enumeration's items (name, value), from its declared type; exact
    /// (FMI 3.0 items are Int64).
    pub items: Vec<(String, i64)>,
    /// Text of the `description` attribute (empty when absent).
    pub description: String,
    /// For outputs: indices (into `variables`) of the variables it depends on
    /// directly; `None` = unknown (assume all inputs).
    pub dependencies: Option<Vec<usize>>,
    /// The variable's FMI 3.0 type (which `fmi3Get`/`fmi3Set` function serves
    /// it); `None` for an FMI 2.0 FMU (its type in FMI 3.0 terms: [`Variable::ty`]).
    pub fmi3_type: Option<fmi3::VarType>,
    /// `displayUnit` (a Real's own, else its declared type's).
    pub display_unit: Option<String>,
    /// For an element of an FMI 3.0 array: where it is in the array whose
    /// value reference is `vr`.
    pub element: Option<ArrayElement>,
}

/// Where an element of an FMI 3.0 array variable is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ArrayElement {
    /// Index of the element in the row-major serialization of the array.
    pub offset: u32,
    /// Number of elements of the array.
    pub len: u32,
}

/// An FMI 3.0 array variable, flattened into [`ModelDescription::variables`].
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    /// The array's name (its elements are `name[i]`, `name[i,j]`, ...).
    pub name: String,
    /// Its size in each dimension (structural parameters at their start values).
    pub shape: Vec<usize>,
    /// Indices into [`ModelDescription::variables`] of its elements, row-major.
    pub elements: Vec<usize>,
}

impl Variable {
    /// How the master names the variable to its unit: the FMU's value
    /// reference and, for an array element, its offset.
    pub fn var_ref(&self) -> VarRef {
        VarRef { vr: self.vr, element: self.element.map(|e| e.offset) }
    }

    /// Whether the value changes only at events (FMI 2.0.4 section 2.2.7): every
    /// Integer, Boolean, String and Enumeration, and a Real that is not
    /// `continuous`. The master holds such a signal over a step; it never
    /// extrapolates it nor counts it in the error estimate.
    pub fn is_discrete(&self) -> bool {
        self.var_type != VarType::Real || self.variability != Variability::Continuous
    }

    /// The exact type: the FMI 3.0 type, or an FMI 2.0 type mapped into FMI
    /// 3.0's (`Real` is `Float64`, `Integer` `Int32`).
    pub fn ty(&self) -> Type {
        match (self.fmi3_type, self.var_type) {
            (Some(t), _) => t,
            (None, VarType::Real) => Type::Float64,
            (None, VarType::Integer) => Type::Int32,
            (None, VarType::Int64) => Type::Int64,
            (None, VarType::UInt64) => Type::UInt64,
            (None, VarType::Boolean) => Type::Boolean,
            (None, VarType::String) => Type::String,
            (None, VarType::Binary) => Type::Binary,
            (None, VarType::Enumeration) => Type::Enumeration,
        }
    }

    /// The type's name as the FMU's standard writes it (FMI 2.0 `Real`, FMI 3.0 `Float32`, ...).
    pub fn type_name(&self) -> &'static str {
        match self.fmi3_type {
            Some(t) => t.as_str(),
            None => self.var_type.as_str(),
        }
    }

    /// The name of an Enumeration's item with `value`.
    pub fn item_name(&self, value: i64) -> Option<&str> {
        self.items.iter().find(|(_, v)| *v == value).map(|(n, _)| n.as_str())
    }
}

#[derive(Clone, Debug)]
/// The parts of `modelDescription.xml` the master uses, read from [`fmi2::ModelDescription`].
pub struct ModelDescription {
    /// `fmiVersion` attribute (2.x or 3.x: other versions are refused).
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid` (FMI 3.0: `instantiationToken`), passed to `fmi2Instantiate` / `fmi3InstantiateCoSimulation`.
    pub guid: String,
    /// `description` (empty when absent).
    pub description: String,
    /// `generationTool` (empty when absent).
    pub generation_tool: String,
    /// The `<CoSimulation>` capabilities (present: checked by [`parse`]; for FMI 3.0
    /// the FMI 3.0 flags mapped onto FMI 2.0's, `canInterpolateInputs` = intermediate
    /// update with inputs declared `intermediateUpdate`).
    pub co_simulation: CoSimulation,
    /// All variables, in file order (value references need not be dense).
    pub variables: Vec<Variable>,
    /// Whether the FMU has a `<CoSimulation>` element. A model-exchange-only FMU has
    /// none; its `co_simulation` then holds the `<ModelExchange>` model identifier and
    /// state capability, which are what the wrapped unit offers.
    pub has_co_simulation: bool,
    /// The `<ModelExchange>` interface of an FMI 2.0 FMU, when it has one.
    pub model_exchange: Option<ModelExchangeInfo>,
    /// Whether `<ModelStructure>` lists `<InitialUnknowns>` (required by the
    /// standard when there are calculated outputs; missing in some exporters).
    pub has_initial_unknowns: bool,
    /// Warnings about the description (e.g. no `<InitialUnknowns>`), passed on to the `System`'s warnings.
    pub warnings: Vec<String>,
    /// FMI 3.0 arrays (their elements are in `variables`).
    pub arrays: Vec<Array>,
    /// Variables of the file that are not in `variables`, with the reason
    /// (FMI 3.0: structural parameters).
    pub left_out: Vec<(String, String)>,
    /// The whole file as typed data.
    pub schema: Schema,
}

/// What the master needs to integrate an FMI 2.0 model-exchange FMU
/// (FMI 2.0.4 section 3.3: `<Derivatives>` defines the state vector's order).
#[derive(Clone, Debug)]
pub struct ModelExchangeInfo {
    /// The `<ModelExchange>` element and its capability flags.
    pub caps: fmi2::ModelExchange,
    /// Reference of each continuous state, in state-vector order.
    pub states: Vec<VarRef>,
    /// Reference of each state derivative, in the same order.
    pub derivatives: Vec<VarRef>,
    /// Name of each state, for messages.
    pub state_names: Vec<String>,
    /// `numberOfEventIndicators`.
    pub event_indicators: usize,
}

fn model_exchange_info(schema: &fmi2::ModelDescription) -> Result<Option<ModelExchangeInfo>, MdError> {
    let Some(caps) = schema.model_exchange.clone() else {
        return Ok(None);
    };
    let vars = &schema.model_variables;
    let (mut states, mut derivatives, mut state_names) = (Vec::new(), Vec::new(), Vec::new());
    for d in &schema.model_structure.derivatives {
        // The reader checked that every index is in 1..=variables.len().
        let dv = &vars[d.index as usize - 1];
        let VariableKind::Real(r) = &dv.kind else {
            return Err(MdError::Unsupported(format!("<Derivatives> lists `{}`, which is not a Real", dv.name)));
        };
        let Some(si) = r.derivative.filter(|&i| i >= 1 && (i as usize) <= vars.len()) else {
            return Err(MdError::Unsupported(format!(
                "<Derivatives> lists `{}`, which has no valid `derivative` attribute (the state it is the derivative of)",
                dv.name
            )));
        };
        let sv = &vars[si as usize - 1];
        states.push(VarRef::scalar(sv.value_reference));
        derivatives.push(VarRef::scalar(dv.value_reference));
        state_names.push(sv.name.clone());
    }
    Ok(Some(ModelExchangeInfo {
        caps,
        states,
        derivatives,
        state_names,
        event_indicators: schema.number_of_event_indicators.unwrap_or(0) as usize,
    }))
}

/// The `<ModelExchange>` interface of an FMI 3.0 FMU on the same view as FMI
/// 2.0's: the states in `<ContinuousStateDerivative>` order (each the variable
/// its derivative's `derivative` attribute names; an array state is all its
/// elements, row-major, as `fmi3GetContinuousStates` serializes them), the
/// `<EventIndicator>` elements counted (an array by its elements), the FMI 3.0
/// capability flags on FMI 2.0's (`completedIntegratorStepNotNeeded` is
/// `needsCompletedIntegratorStep = false`). `variables` and `index` (the FMU's
/// value references -> indices of the view's variables, aliases left out) are [`parse3`]'s.
fn model_exchange_info3(
    schema: &fmi3::ModelDescription,
    variables: &[Variable],
    index: &std::collections::HashMap<u32, Vec<usize>>,
) -> Result<Option<ModelExchangeInfo>, MdError> {
    let Some(me) = &schema.model_exchange else { return Ok(None) };
    let (mut states, mut derivatives, mut state_names) = (Vec::new(), Vec::new(), Vec::new());
    let view = |vr: u32, what: &str| -> Result<&Vec<usize>, MdError> {
        index.get(&vr).ok_or_else(|| {
            let name = schema.by_value_reference(vr).map_or("?", |v| v.name.as_str());
            MdError::Unsupported(format!("model exchange: the {what} `{name}` (valueReference {vr}) is not imported{}", if name == "?" { "" } else { " (see its warning)" }))
        })
    };
    for d in &schema.model_structure.continuous_state_derivatives {
        // The reader checked that the value reference names a variable.
        let dv = schema.by_value_reference(d.value_reference).ok_or_else(|| MdError::Unsupported(format!("<ContinuousStateDerivative valueReference=\"{}\"> names no variable", d.value_reference)))?;
        let fmi3::VariableKind::Float(f) = &dv.kind else {
            return Err(MdError::Unsupported(format!("<ContinuousStateDerivative> lists `{}`, which is not a Float64", dv.name)));
        };
        let Some(state) = f.derivative.filter(|vr| schema.by_value_reference(*vr).is_some()) else {
            return Err(MdError::Unsupported(format!(
                "<ContinuousStateDerivative> lists `{}`, which has no valid `derivative` attribute (the state it is the derivative of)",
                dv.name
            )));
        };
        let (xs, dxs) = (view(state, "state")?, view(d.value_reference, "state derivative")?);
        if xs.len() != dxs.len() {
            return Err(MdError::Unsupported(format!("state derivative `{}` has {} elements, its state {}", dv.name, dxs.len(), xs.len())));
        }
        for (&x, &dx) in xs.iter().zip(dxs) {
            states.push(variables[x].var_ref());
            derivatives.push(variables[dx].var_ref());
            state_names.push(variables[x].name.clone());
        }
    }
    let event_indicators = schema.model_structure.event_indicators.iter().map(|z| index.get(&z.value_reference).map_or(1, Vec::len)).sum();
    let caps = fmi2::ModelExchange {
        model_identifier: me.model_identifier.clone(),
        needs_execution_tool: me.needs_execution_tool,
        completed_integrator_step_not_needed: !me.needs_completed_integrator_step,
        can_be_instantiated_only_once_per_process: me.can_be_instantiated_only_once_per_process,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: me.can_get_and_set_fmu_state,
        can_serialize_fmu_state: me.can_serialize_fmu_state,
        provides_directional_derivative: me.provides_directional_derivatives,
        source_files: Vec::new(),
    };
    Ok(Some(ModelExchangeInfo { caps, states, derivatives, state_names, event_indicators }))
}

/// The whole model description as `fmi-schema` read it, by FMI version.
#[derive(Clone, Debug)]
pub enum Schema {
    /// An FMI 2.0 description.
    Fmi2(Box<fmi2::ModelDescription>),
    /// An FMI 3.0 description.
    Fmi3(Box<fmi3::ModelDescription>),
}

impl ModelDescription {
    /// Whether this is an FMI 3.0 FMU.
    pub fn is_fmi3(&self) -> bool {
        matches!(self.schema, Schema::Fmi3(_))
    }
    /// The variable named `name`.
    pub fn find(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }
    /// Index into [`ModelDescription::variables`] of the variable named `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }
    /// The FMI 3.0 array named `name`.
    pub fn array(&self, name: &str) -> Option<&Array> {
        self.arrays.iter().find(|a| a.name == name)
    }
    /// Why `name` is no variable of the view: `" (left out: reason)"`, or
    /// `" (an array of shape [..]: ...)"`, or empty when the file has no such variable.
    pub fn why_missing(&self, name: &str) -> String {
        if let Some(a) = self.array(name) {
            return format!(" (`{name}` is an array of shape {:?}: name an element, `{name}[1]`)", a.shape);
        }
        match self.left_out.iter().find(|(n, _)| n == name) {
            Some((_, why)) => format!(" (left out: {why})"),
            None => String::new(),
        }
    }
}

/// Why a model description is refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MdError {
    #[error("FMI version {0} is not supported (this master imports FMI 2.0 and 3.0 co-simulation FMUs)")]
    /// `fmiVersion` is neither 2.x nor 3.x.
    Version(String),
    #[error("{0}")]
    /// An FMI 3.0 feature this master does not import (arrays, clocks, structural parameters), named.
    Unsupported(String),
    #[error("the FMU declares neither <CoSimulation> nor <ModelExchange>: no interface this master can run")]
    /// Neither a `<CoSimulation>` nor a `<ModelExchange>` element.
    ModelExchangeOnly,
    #[error("invalid modelDescription.xml: {0}")]
    /// The XML is malformed or breaks FMI 2.0 (with element, attribute and line).
    Xml(#[from] fmi_schema::Error),
}

fn variable(md: &fmi2::ModelDescription, v: &fmi2::ScalarVariable) -> Variable {
    let start = match &v.kind {
        VariableKind::Real(r) => r.start.map(StartValue::Real),
        VariableKind::Integer(i) => i.start.map(StartValue::Integer),
        VariableKind::Enumeration(e) => e.start.map(StartValue::Integer),
        VariableKind::Boolean(b) => b.start.map(StartValue::Boolean),
        VariableKind::String(s) => s.start.clone().map(StartValue::String),
    };
    let declared_type = match &v.kind {
        VariableKind::Real(r) => r.declared_type.clone(),
        VariableKind::Integer(i) => i.declared_type.clone(),
        VariableKind::Enumeration(e) => Some(e.declared_type.clone()),
        VariableKind::Boolean(b) => b.declared_type.clone(),
        VariableKind::String(s) => s.declared_type.clone(),
    };
    let declared = declared_type.as_deref().and_then(|t| md.simple_type(t)).map(|t| &t.kind);
    let int = |x: Option<i32>| x.map(f64::from);
    // (own min, own max, the declared type's min, max)
    let (min, max, type_min, type_max) = match (&v.kind, declared) {
        (VariableKind::Real(r), t) => {
            let t = match t {
                Some(fmi2::SimpleTypeKind::Real(t)) => (t.min, t.max),
                _ => (None, None),
            };
            (r.attributes.min, r.attributes.max, t.0, t.1)
        }
        (VariableKind::Integer(i), t) => {
            let t = match t {
                Some(fmi2::SimpleTypeKind::Integer(t)) => (int(t.min), int(t.max)),
                _ => (None, None),
            };
            (int(i.attributes.min), int(i.attributes.max), t.0, t.1)
        }
        (VariableKind::Enumeration(e), _) => (int(e.attributes.min), int(e.attributes.max), None, None),
        _ => (None, None, None, None),
    };
    let display_unit = match (&v.kind, declared) {
        (VariableKind::Real(r), Some(fmi2::SimpleTypeKind::Real(t))) => r.attributes.display_unit.clone().or_else(|| t.display_unit.clone()),
        (VariableKind::Real(r), _) => r.attributes.display_unit.clone(),
        _ => None,
    };
    let items = match declared {
        Some(fmi2::SimpleTypeKind::Enumeration(e)) if v.var_type() == fmi2::VarType::Enumeration => {
            e.items.iter().map(|i| (i.name.clone(), i64::from(i.value))).collect()
        }
        _ => Vec::new(),
    };
    Variable {
        name: v.name.clone(),
        vr: v.value_reference,
        causality: v.causality,
        variability: v.variability,
        var_type: VarType::of_fmi2(v.var_type()),
        start,
        unit: md.unit_of(v).map(str::to_string),
        display_unit,
        declared_type,
        min: min.or(type_min),
        max: max.or(type_max),
        items,
        description: v.description.clone().unwrap_or_default(),
        dependencies: None,
        fmi3_type: None,
        element: None,
    }
}

/// An FMI 3.0 integer start value or bound as an `i32`, if it fits.
fn to_i32(x: i128) -> Option<i32> {
    i32::try_from(x).ok()
}

/// The master's view of one FMI 3.0 variable, before arrays are flattened: the
/// variable (its `start` unset) and its start values, one per element.
fn variable3(md: &fmi3::ModelDescription, v: &fmi3::Variable) -> Result<(Variable, Vec<StartValue>), MdError> {
    use fmi3::VarType as T;
    let name = &v.name;
    if v.var_type == T::Clock || v.clocks.is_some() {
        return Err(MdError::Unsupported(format!(
            "variable `{name}` is or depends on a clock; FMI 3.0 clocks are not supported: they need scheduled execution (the Clocks Reference FMU has nothing else) or clocked co-simulation (clock ticks, fmi3ActivateModelPartition), which this master does not implement"
        )));
    }
    let Some(causality) = v.causality.to_fmi2() else {
        return Err(MdError::Unsupported(format!(
            "variable `{name}` has causality \"{}\", which this master does not import",
            v.causality
        )));
    };
    let declared = v.declared_type.as_deref().and_then(|t| md.type_definition(t)).map(|t| &t.kind);
    let mut display_unit = None;
    let int_bounds = |a: &fmi3::IntegerAttributes| -> (Option<f64>, Option<f64>) {
        (a.min.map(|x| x as f64), a.max.map(|x| x as f64))
    };
    let int_starts = |i: &fmi3::IntegerVariable| -> Result<Vec<StartValue>, MdError> {
        let mut out = Vec::new();
        for x in i.start.as_deref().unwrap_or_default() {
            let x = to_i32(*x).ok_or_else(|| {
                MdError::Unsupported(format!("variable `{name}`: start value {x} does not fit a 32-bit integer"))
            })?;
            out.push(StartValue::Integer(x));
        }
        Ok(out)
    };
    let (var_type, starts, min, max, items) = match (&v.kind, v.var_type) {
        (fmi3::VariableKind::Float(f), T::Float64 | T::Float32) => {
            let (tmin, tmax) = match declared {
                Some(fmi3::TypeDefinitionKind::Float(t)) => (t.min, t.max),
                _ => (None, None),
            };
            display_unit = f.attributes.display_unit.clone().or_else(|| match declared {
                Some(fmi3::TypeDefinitionKind::Float(t)) => t.display_unit.clone(),
                _ => None,
            });
            let starts = f.start.as_deref().unwrap_or_default().iter().map(|&x| StartValue::Real(x)).collect();
            (VarType::Real, starts, f.attributes.min.or(tmin), f.attributes.max.or(tmax), Vec::new())
        }
        (fmi3::VariableKind::Integer(i), T::Int8 | T::UInt8 | T::Int16 | T::UInt16 | T::Int32) => {
            let (tmin, tmax) = match declared {
                Some(fmi3::TypeDefinitionKind::Integer(t)) => int_bounds(t),
                _ => (None, None),
            };
            // Undeclared bounds are the C type's range (an Int8 holds -128..127).
            let (rmin, rmax) = match v.var_type.integer_range().filter(|_| v.var_type != T::Int32) {
                Some((lo, hi)) => (Some(lo as f64), Some(hi as f64)),
                None => (None, None),
            };
            let (min, max) = int_bounds(&i.attributes);
            (VarType::Integer, int_starts(i)?, min.or(tmin).or(rmin), max.or(tmax).or(rmax), Vec::new())
        }
        (fmi3::VariableKind::Integer(i), T::UInt32 | T::Int64 | T::UInt64) => {
            // Carried exactly: UInt32 and Int64 as i64, UInt64 as u64; the
            // carrier's range is the type's, so only declared bounds are kept.
            let (tmin, tmax) = match declared {
                Some(fmi3::TypeDefinitionKind::Integer(t)) => int_bounds(t),
                _ => (None, None),
            };
            let (min, max) = int_bounds(&i.attributes);
            let (lo, hi) = v.var_type.integer_range().unwrap_or((0, 0));
            let mut starts = Vec::new();
            for &x in i.start.as_deref().unwrap_or_default() {
                if x < lo || x > hi {
                    return Err(MdError::Unsupported(format!("variable `{name}`: start value {x} is outside the range of {}", v.var_type)));
                }
                // In range of the type, so of its carrier.
                starts.push(match v.var_type {
                    T::UInt64 => StartValue::UInt64(x as u64),
                    _ => StartValue::Int64(x as i64),
                });
            }
            let carrier = if v.var_type == T::UInt64 { VarType::UInt64 } else { VarType::Int64 };
            (carrier, starts, min.or(tmin), max.or(tmax), Vec::new())
        }
        (fmi3::VariableKind::Binary(b, _), T::Binary) if v.dimensions.is_empty() => {
            let mut starts = Vec::new();
            for text in b.iter().take(1) {
                let bytes = unhex(text).ok_or_else(|| {
                    MdError::Unsupported(format!("variable `{name}`: start value `{text}` is not hex text (two hex digits a byte)"))
                })?;
                starts.push(StartValue::Binary(bytes));
            }
            (VarType::Binary, starts, None, None, Vec::new())
        }
        (fmi3::VariableKind::Binary(..), T::Binary) => {
            return Err(MdError::Unsupported(format!(
                "variable `{name}` is a Binary array; this master imports Binary scalars only"
            )))
        }
        (fmi3::VariableKind::Enumeration(e), T::Enumeration) => {
            // FMI 3.0 items are Int64 (`xs:long`), kept exactly; the values
            // travel as `i32` (`Enumeration`) when every item and the start
            // fit one, else as `i64` (`Int64`, exact for every item). The
            // bounds do not decide (a value is an item): so the variables of
            // one enumeration type share a carrier, but for a start that is
            // no item of 32 bits.
            let items: Vec<(String, i64)> = match declared {
                Some(fmi3::TypeDefinitionKind::Enumeration(t)) => t.items.iter().map(|it| (it.name.clone(), it.value)).collect(),
                _ => Vec::new(),
            };
            let (min, max) = int_bounds(&e.attributes);
            let start = e.start.as_deref().unwrap_or_default();
            let narrow = items.iter().all(|(_, x)| i32::try_from(*x).is_ok()) && start.iter().all(|x| i32::try_from(*x).is_ok());
            if narrow {
                (VarType::Enumeration, int_starts(e)?, min, max, items)
            } else {
                let mut starts = Vec::new();
                for &x in start {
                    // (fmi-schema's reader checked it is in Int64's range.)
                    let x = i64::try_from(x).map_err(|_| MdError::Unsupported(format!("variable `{name}`: start value {x} is outside the range of Enumeration (Int64)")))?;
                    starts.push(StartValue::Int64(x));
                }
                (VarType::Int64, starts, min, max, items)
            }
        }
        (fmi3::VariableKind::Boolean(b), T::Boolean) => {
            let starts = b.as_deref().unwrap_or_default().iter().map(|&x| StartValue::Boolean(x)).collect();
            (VarType::Boolean, starts, None, None, Vec::new())
        }
        (fmi3::VariableKind::String(s), T::String) if v.dimensions.is_empty() => {
            (VarType::String, s.iter().take(1).cloned().map(StartValue::String).collect(), None, None, Vec::new())
        }
        (fmi3::VariableKind::String(_), T::String) => {
            return Err(MdError::Unsupported(format!(
                "variable `{name}` is a String array; this master imports String scalars only"
            )))
        }
        (_, t) => {
            return Err(MdError::Unsupported(format!(
                "variable `{name}`: its type {t} does not match its element's attributes"
            )))
        }
    };
    Ok((
        Variable {
            name: name.clone(),
            vr: v.value_reference,
            causality,
            variability: v.variability,
            var_type,
            start: None,
            unit: md.unit_of(v).map(str::to_string),
            display_unit,
            declared_type: v.declared_type.clone(),
            min,
            max,
            items,
            description: v.description.clone().unwrap_or_default(),
            dependencies: None,
            fmi3_type: Some(v.var_type),
            element: None,
        },
        starts,
    ))
}

/// The variable `name` that FMI 3.0 `<Alias>` `a` makes of `of` (or of one of
/// its elements): the same value reference, type, causality and start, with
/// the alias's description and display unit where it gives them.
fn aliased(of: &Variable, a: &super::alias::Alias, name: String) -> Variable {
    Variable {
        name,
        description: a.description.clone().unwrap_or_else(|| of.description.clone()),
        display_unit: a.display_unit.clone().or_else(|| of.display_unit.clone()),
        ..of.clone()
    }
}

/// The size of one `<Dimension>`: its `start`, or the start value of the
/// structural parameter (or constant) it names.
fn dimension_size(md: &fmi3::ModelDescription, array: &str, d: &fmi3::Dimension) -> Result<usize, MdError> {
    let bad = |why: String| MdError::Unsupported(format!("array `{array}`: {why}"));
    let size = match (d.start, d.value_reference) {
        (Some(n), _) => n,
        (None, Some(vr)) => {
            let Some(p) = md.model_variables.iter().find(|p| p.value_reference == vr) else {
                return Err(bad(format!("a <Dimension> names value reference {vr}, which no variable has")));
            };
            let start = match &p.kind {
                fmi3::VariableKind::Integer(i) => i.start.as_deref().and_then(|s| s.first().copied()),
                _ => None,
            };
            let Some(n) = start.and_then(|n| u64::try_from(n).ok()) else {
                return Err(bad(format!("its size `{}` has no non-negative integer start value", p.name)));
            };
            n
        }
        (None, None) => return Err(bad("a <Dimension> has neither start nor valueReference".into())),
    };
    usize::try_from(size).map_err(|_| bad(format!("size {size} is too large")))
}

/// The element names of an array of `shape`, row-major: `y[1]`, `A[1,2]`.
fn element_names(name: &str, shape: &[usize]) -> Vec<String> {
    let len: usize = shape.iter().product();
    (0..len)
        .map(|mut k| {
            let mut idx = vec![0; shape.len()];
            for (d, &n) in shape.iter().enumerate().rev() {
                idx[d] = k % n + 1;
                k /= n;
            }
            let idx: Vec<String> = idx.iter().map(|i| i.to_string()).collect();
            format!("{name}[{}]", idx.join(","))
        })
        .collect()
}

/// Parse and check an FMI 3.0 description (see the module docs for the mapping).
fn parse3(xml: &str, fmi_version: String) -> Result<ModelDescription, MdError> {
    let schema = fmi3::read(xml)?;
    // A model-exchange-only FMU: what the master's wrapper offers, as for FMI 2.0.
    let cs = match (&schema.co_simulation, &schema.model_exchange) {
        (Some(cs), _) => cs.clone(),
        (None, Some(me)) => fmi3::CoSimulation {
            model_identifier: me.model_identifier.clone(),
            needs_execution_tool: me.needs_execution_tool,
            can_be_instantiated_only_once_per_process: me.can_be_instantiated_only_once_per_process,
            can_get_and_set_fmu_state: me.can_get_and_set_fmu_state,
            can_serialize_fmu_state: me.can_serialize_fmu_state,
            provides_directional_derivatives: me.provides_directional_derivatives,
            can_handle_variable_communication_step_size: true,
            ..fmi3::CoSimulation::default()
        },
        (None, None) => return Err(MdError::ModelExchangeOnly),
    };
    let warnings = Vec::new();
    let mut left_out = Vec::new();
    let aliases = super::alias::read(xml);
    let mut variables: Vec<Variable> = Vec::new();
    let mut arrays = Vec::new();
    // The FMU's value references -> indices of the view's variables (all
    // elements of an array, which share the array's value reference).
    let mut index: std::collections::HashMap<u32, Vec<usize>> = std::collections::HashMap::new();
    // The rows of `variables` that are aliases (the same values under another name).
    let mut alias_rows = std::collections::HashSet::new();
    for v in &schema.model_variables {
        if v.causality == fmi3::Causality::StructuralParameter {
            let start = match &v.kind {
                fmi3::VariableKind::Integer(i) => i.start.as_deref().and_then(|s| s.first()).map(|x| x.to_string()),
                _ => None,
            };
            left_out.push((
                v.name.clone(),
                format!(
                    "a structural parameter, fixed at its start value {} (this master has no configuration mode)",
                    start.unwrap_or_else(|| "(none)".into())
                ),
            ));
            continue;
        }
        let (var, starts) = variable3(&schema, v)?;
        if v.dimensions.is_empty() {
            if starts.len() > 1 {
                return Err(MdError::Unsupported(format!("variable `{}`: a scalar with {} start values", v.name, starts.len())));
            }
            index.entry(v.value_reference).or_default().push(variables.len());
            variables.push(Variable { start: starts.into_iter().next(), ..var });
            for a in aliases.iter().filter(|a| a.of == v.name) {
                index.entry(v.value_reference).or_default().push(variables.len());
                alias_rows.insert(variables.len());
                variables.push(aliased(&variables[variables.len() - 1], a, a.name.clone()));
            }
            continue;
        }
        let shape = v.dimensions.iter().map(|d| dimension_size(&schema, &v.name, d)).collect::<Result<Vec<_>, _>>()?;
        let names = element_names(&v.name, &shape);
        let len = names.len();
        // One start value per element (or one for every element).
        let start_of = |k: usize| match starts.len() {
            0 => Ok(None),
            1 => Ok(Some(starts[0].clone())),
            n if n == len => Ok(Some(starts[k].clone())),
            n => Err(MdError::Unsupported(format!("array `{}` of {len} elements has {n} start values", v.name))),
        };
        let too_large = || MdError::Unsupported(format!("array `{}`: {len} elements are more than this master addresses (2^32)", v.name));
        let len32 = u32::try_from(len).map_err(|_| too_large())?;
        let mut elements = Vec::with_capacity(len);
        for (offset, name) in names.into_iter().enumerate() {
            index.entry(v.value_reference).or_default().push(variables.len());
            elements.push(variables.len());
            variables.push(Variable {
                name,
                vr: v.value_reference,
                start: start_of(offset)?,
                element: Some(ArrayElement { offset: u32::try_from(offset).map_err(|_| too_large())?, len: len32 }),
                ..var.clone()
            });
        }
        // An alias of an array is an array of the same elements under its own names.
        for a in aliases.iter().filter(|a| a.of == v.name) {
            let mut alias_elements = Vec::with_capacity(len);
            for (k, name) in element_names(&a.name, &shape).into_iter().enumerate() {
                index.entry(v.value_reference).or_default().push(variables.len());
                alias_rows.insert(variables.len());
                alias_elements.push(variables.len());
                variables.push(aliased(&variables[elements[k]], a, name));
            }
            arrays.push(Array { name: a.name.clone(), shape: shape.clone(), elements: alias_elements });
        }
        arrays.push(Array { name: v.name.clone(), shape, elements });
    }
    for u in &schema.model_structure.outputs {
        let Some(outs) = index.get(&u.value_reference) else { continue };
        // A dependency on a variable left out is dropped: it is never set. An
        // array depends on every element of the arrays it names.
        let deps: Option<Vec<usize>> = u
            .dependencies
            .as_ref()
            .map(|d| d.iter().filter_map(|vr| index.get(vr)).flatten().copied().collect());
        for &i in outs {
            variables[i].dependencies = deps.clone();
        }
    }
    let has_initial_unknowns = !schema.model_structure.initial_unknowns.is_empty();
    // The states and indicators are the variables themselves, not their aliases.
    let own: std::collections::HashMap<u32, Vec<usize>> =
        index.iter().map(|(vr, rows)| (*vr, rows.iter().copied().filter(|r| !alias_rows.contains(r)).collect())).collect();
    let model_exchange = model_exchange_info3(&schema, &variables, &own)?;
    let has_co_simulation = schema.co_simulation.is_some();
    let co_simulation = CoSimulation {
        model_identifier: cs.model_identifier.clone(),
        needs_execution_tool: cs.needs_execution_tool,
        can_handle_variable_communication_step_size: cs.can_handle_variable_communication_step_size,
        // FMI 3.0's counterpart: intermediate update, in which the FMU asks for
        // inputs declared `intermediateUpdate` at times inside the step (fmi/local3.rs).
        // A model-exchange-only FMU's wrapper keeps the input derivatives itself.
        can_interpolate_inputs: !has_co_simulation
            || cs.provides_intermediate_update
            && schema.model_variables.iter().any(|v| {
                v.causality == fmi3::Causality::Input && v.var_type == fmi3::VarType::Float64 && v.intermediate_update == Some(true)
            }),
        // fmi3GetOutputDerivatives is not used by this import yet.
        max_output_derivative_order: 0,
        can_run_asynchronuously: false,
        can_be_instantiated_only_once_per_process: cs.can_be_instantiated_only_once_per_process,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: cs.can_get_and_set_fmu_state,
        can_serialize_fmu_state: cs.can_serialize_fmu_state,
        provides_directional_derivative: cs.provides_directional_derivatives,
        source_files: Vec::new(),
    };
    Ok(ModelDescription {
        fmi_version,
        model_name: schema.model_name.clone(),
        guid: schema.instantiation_token.clone(),
        description: schema.about.description.clone().unwrap_or_default(),
        generation_tool: schema.about.generation_tool.clone().unwrap_or_default(),
        co_simulation,
        variables,
        has_co_simulation,
        model_exchange,
        has_initial_unknowns,
        warnings,
        arrays,
        left_out,
        schema: Schema::Fmi3(Box::new(schema)),
    })
}

/// Parse and check a model description.
pub fn parse(xml: &str) -> Result<ModelDescription, MdError> {
    let fmi_version = fmi_schema::fmi_version(xml)?.unwrap_or_else(|| "unknown".into());
    if fmi_version.starts_with("3.") {
        return parse3(xml, fmi_version);
    }
    if !fmi_version.starts_with("2.") {
        return Err(MdError::Version(fmi_version));
    }
    let schema = fmi2::read(xml)?;
    let model_exchange = model_exchange_info(&schema)?;
    let has_co_simulation = schema.co_simulation.is_some();
    let co_simulation = match (&schema.co_simulation, &model_exchange) {
        (Some(cs), _) => cs.clone(),
        // What the master's wrapper of the model-exchange interface offers.
        (None, Some(me)) => CoSimulation {
            model_identifier: me.caps.model_identifier.clone(),
            needs_execution_tool: me.caps.needs_execution_tool,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: true,
            can_be_instantiated_only_once_per_process: me.caps.can_be_instantiated_only_once_per_process,
            can_not_use_memory_management_functions: me.caps.can_not_use_memory_management_functions,
            can_get_and_set_fmu_state: me.caps.can_get_and_set_fmu_state,
            can_serialize_fmu_state: me.caps.can_serialize_fmu_state,
            provides_directional_derivative: me.caps.provides_directional_derivative,
            ..CoSimulation::default()
        },
        (None, None) => return Err(MdError::ModelExchangeOnly),
    };
    let mut variables: Vec<Variable> = schema.model_variables.iter().map(|v| variable(&schema, v)).collect();
    // The reader checked that every index is in 1..=variables.len().
    for u in &schema.model_structure.outputs {
        variables[u.index as usize - 1].dependencies =
            u.dependencies.as_ref().map(|d| d.iter().map(|&j| j as usize - 1).collect());
    }
    let mut warnings = Vec::new();
    let has_initial_unknowns = !schema.model_structure.initial_unknowns.is_empty();
    if !has_initial_unknowns && variables.iter().any(|v| v.causality == Causality::Output) {
        warnings.push("modelDescription.xml has no <InitialUnknowns>; assuming every output is calculated during initialization".into());
    }
    Ok(ModelDescription {
        fmi_version,
        model_name: schema.model_name.clone(),
        guid: schema.guid.clone(),
        description: schema.about.description.clone().unwrap_or_default(),
        generation_tool: schema.about.generation_tool.clone().unwrap_or_default(),
        co_simulation,
        variables,
        has_co_simulation,
        model_exchange,
        has_initial_unknowns,
        warnings,
        arrays: Vec::new(),
        left_out: Vec::new(),
        schema: Schema::Fmi2(Box::new(schema)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    // Hand-written per the FMI 2.0.4 standard, section 2.2 (schema fmi2ModelDescription.xsd).
    const MD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{abc}" generationTool="hand">
  <CoSimulation modelIdentifier="m" canGetAndSetFMUstate="true" canInterpolateInputs="true"/>
  <UnitDefinitions><Unit name="N"/></UnitDefinitions>
  <TypeDefinitions><SimpleType name="Force"><Real unit="N"/></SimpleType></TypeDefinitions>
  <LogCategories><Category name="logAll"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="1"/>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed"><Real start="2.5" unit="N/m"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="input"><Real start="0" unit="m"/></ScalarVariable>
    <ScalarVariable name="f" valueReference="2" causality="output"><Real declaredType="Force"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="3" causality="parameter" variability="fixed"><Boolean start="true"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="3" dependencies="2"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn parses_variables_capabilities_and_dependencies() {
        let md = parse(MD).unwrap();
        assert_eq!(md.guid, "{abc}");
        assert!(md.co_simulation.can_get_and_set_fmu_state);
        assert!(md.co_simulation.can_interpolate_inputs);
        assert!(!md.co_simulation.provides_directional_derivative);
        assert_eq!(md.variables.len(), 4);
        assert_eq!(md.variables[0].start, Some(StartValue::Real(2.5)));
        // unit comes from the declared type
        assert_eq!(md.variables[2].unit.as_deref(), Some("N"));
        assert_eq!(md.variables[2].dependencies, Some(vec![1]));
        assert_eq!(md.variables[3].start, Some(StartValue::Boolean(true)));
        // no InitialUnknowns: accepted with a warning
        assert!(!md.has_initial_unknowns);
        assert_eq!(md.warnings.len(), 1);
    }

    #[test]
    fn reads_reference_fmus_with_typed_causality_units_and_dependencies() {
        // The Reference FMUs' descriptions (fmi-schema/tests/data, BSD-2-Clause).
        let md = parse(include_str!("../../../fmi-schema/tests/data/Feedthrough.xml")).unwrap();
        let out = md.find("Float64_continuous_output").unwrap();
        assert_eq!((out.causality, out.variability), (Causality::Output, Variability::Continuous));
        // <Unknown index="5" dependencies="4"/>: 1-based in the file, 0-based here.
        assert_eq!(out.dependencies, Some(vec![md.index_of("Float64_continuous_input").unwrap()]));
        let e = md.find("Enumeration_input").unwrap();
        assert_eq!((e.var_type, e.start.clone()), (VarType::Enumeration, Some(StartValue::Integer(1))));
        assert_eq!(md.find("String_input").unwrap().start, Some(StartValue::String("Set me!".into())));
        assert_eq!(md.find("time").unwrap().causality, Causality::Independent);
        assert!(md.has_initial_unknowns && md.warnings.is_empty());

        let ball = parse(include_str!("../../../fmi-schema/tests/data/BouncingBall.xml")).unwrap();
        assert_eq!(ball.find("v").unwrap().unit.as_deref(), Some("m/s"));
        assert_eq!(ball.find("v_min").unwrap().causality, Causality::Local);
        assert_eq!(ball.find("h").unwrap().dependencies, Some(vec![]));

        // The model-exchange interface: states in <Derivatives> order (h, v: der(h) is
        // variable 3 with derivative="2", der(v) variable 5 with derivative="4"), one indicator.
        let me = ball.model_exchange.as_ref().unwrap();
        assert_eq!(me.state_names, ["h", "v"]);
        assert_eq!((me.states.clone(), me.derivatives.clone()), ([1, 3].map(VarRef::scalar).to_vec(), [2, 4].map(VarRef::scalar).to_vec()));
        assert_eq!(me.event_indicators, 1);

        // Stair: an output without dependencies attribute and no <InitialUnknowns>.
        let stair = parse(include_str!("../../../fmi-schema/tests/data/Stair.xml")).unwrap();
        assert_eq!(stair.find("counter").unwrap().dependencies, None);
        assert!(!stair.has_initial_unknowns);
        assert_eq!(stair.warnings.len(), 1);
    }

    #[test]
    fn refuses_fmi1_and_fmi4_and_reads_model_exchange_only() {
        assert_eq!(
            parse(&MD.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"")).unwrap_err(),
            MdError::Version("1.0".into())
        );
        assert_eq!(
            parse(&MD.replace("fmiVersion=\"2.0\"", "fmiVersion=\"4.0\"")).unwrap_err(),
            MdError::Version("4.0".into())
        );
        // FMI 3.0 is read by the FMI 3.0 reader (this FMI 2.0 text is not FMI 3.0).
        assert!(matches!(
            parse(&MD.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"")).unwrap_err(),
            MdError::Xml(_)
        ));
        let me = MD.replace("<CoSimulation modelIdentifier=\"m\" canGetAndSetFMUstate=\"true\" canInterpolateInputs=\"true\"/>", "<ModelExchange modelIdentifier=\"m\"/>");
        // Model exchange only: read, with the wrapper's capabilities in `co_simulation`.
        let me = parse(&me).unwrap();
        assert!(!me.has_co_simulation);
        assert_eq!(me.co_simulation.model_identifier, "m");
        assert!(me.model_exchange.is_some_and(|m| m.states.is_empty() && m.event_indicators == 0));
        assert!(matches!(
            parse("<fmiModelDescription fmiVersion=\"2.0\"><ModelVariables>").unwrap_err(),
            MdError::Xml(_)
        ));
        // an unknown causality is refused, naming it
        let bad = MD.replace("causality=\"input\"", "causality=\"inlet\"");
        let err = parse(&bad).unwrap_err().to_string();
        assert!(err.contains("causality=\"inlet\"") && err.contains("line 10"), "{err}");
    }

    #[test]
    fn fmi3_types_map_onto_exact_carriers_and_aliases_are_variables() {
        // The Reference FMUs' FMI 3.0 descriptions (fmi-schema/tests/data/fmi3, BSD-2-Clause).
        let md = parse(include_str!("../../../fmi-schema/tests/data/fmi3/Feedthrough.xml")).unwrap();
        let carrier = |n: &str| {
            let v = md.find(n).unwrap();
            (v.var_type, v.ty(), v.type_name())
        };
        assert_eq!(carrier("Int64_input"), (VarType::Int64, Type::Int64, "Int64"));
        assert_eq!(carrier("UInt32_output"), (VarType::Int64, Type::UInt32, "UInt32"));
        assert_eq!(carrier("UInt64_input"), (VarType::UInt64, Type::UInt64, "UInt64"));
        assert_eq!(carrier("Float32_continuous_input"), (VarType::Real, Type::Float32, "Float32"));
        // <Start value="666f6f"/>: the bytes of "foo".
        assert_eq!(md.find("Binary_input").unwrap().start, Some(StartValue::Binary(b"foo".to_vec())));
        assert!(md.left_out.is_empty() && md.warnings.is_empty());
        // An FMI 2.0 Real is a Float64, its Integer an Int32.
        let md2 = parse(MD).unwrap();
        assert_eq!((md2.find("k").unwrap().ty(), md2.find("k").unwrap().type_name()), (Type::Float64, "Real"));

        // Starts a double cannot hold stay exact; one outside the type is refused by name.
        let xml = |body: &str| {
            format!(
                r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t"><CoSimulation modelIdentifier="m"/><ModelVariables><Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>{body}</ModelVariables><ModelStructure/></fmiModelDescription>"#
            )
        };
        let md = parse(&xml(r#"<Int64 name="a" valueReference="1" causality="parameter" variability="fixed" start="4611686018427387905"/><UInt64 name="b" valueReference="2" causality="parameter" variability="fixed" start="18446744073709551615"/>"#)).unwrap();
        assert_eq!(md.find("a").unwrap().start, Some(StartValue::Int64((1 << 62) + 1)));
        assert_eq!(md.find("b").unwrap().start, Some(StartValue::UInt64(u64::MAX)));
        // (fmi-schema's reader checks ranges and hex text first.)
        let err = parse(&xml(r#"<UInt32 name="c" valueReference="1" causality="parameter" variability="fixed" start="-1"/>"#)).unwrap_err().to_string();
        assert!(err.contains(r#"UInt32 "c": start="-1""#), "{err}");
        let err = parse(&xml(r#"<Binary name="d" valueReference="1" causality="parameter" variability="fixed"><Start value="0g"/></Binary>"#)).unwrap_err().to_string();
        assert!(err.contains(r#"Binary "d" > Start: value="0g""#), "{err}");

        // BouncingBall's <Alias name="h_ft" description="Position in feet" displayUnit="ft"/> of `h`.
        let ball = parse(include_str!("../../../fmi-schema/tests/data/fmi3/BouncingBall.xml")).unwrap();
        let (h, ft) = (ball.find("h").unwrap(), ball.find("h_ft").unwrap());
        assert_eq!((ft.vr, ft.causality, ft.var_type, ft.start.clone()), (h.vr, h.causality, h.var_type, h.start.clone()));
        assert_eq!((ft.display_unit.as_deref(), ft.description.as_str()), (Some("ft"), "Position in feet"));
        assert_eq!((h.display_unit.as_deref(), ft.unit.as_deref()), (None, Some("m")));
        assert_eq!(ft.dependencies, h.dependencies);
        assert_eq!(hex(&[0, 0xab, 0x10]), "00ab10");
        assert_eq!(unhex("0x00 AB10"), Some(vec![0, 0xab, 0x10]));
        assert_eq!(unhex("abc"), None);
    }

    #[test]
    fn fmi3_enumeration_items_beyond_32_bits_are_exact() {
        // Hand-written per FMI 3.0.2 section 2.4.3 (items are xs:long): an item
        // of 3e9 (above 2^31 - 1 = 2147483647) and one of 2^62 + 1.
        let xml = r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t"><CoSimulation modelIdentifier="m"/>
<TypeDefinitions>
  <EnumerationType name="Wide"><Item name="small" value="-1"/><Item name="big" value="3000000000"/><Item name="huge" value="4611686018427387905"/></EnumerationType>
  <EnumerationType name="Narrow"><Item name="a" value="1"/><Item name="b" value="2147483647"/></EnumerationType>
</TypeDefinitions>
<ModelVariables><Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
  <Enumeration name="w" valueReference="1" declaredType="Wide" causality="parameter" variability="fixed" start="3000000000"/>
  <Enumeration name="v" valueReference="4" declaredType="Wide" causality="parameter" variability="fixed" start="-1"/>
  <Enumeration name="n" valueReference="2" declaredType="Narrow" causality="parameter" variability="fixed" start="2147483647"/>
  <Enumeration name="m" valueReference="3" declaredType="Narrow" causality="parameter" variability="fixed" start="1" max="2147483648"/>
</ModelVariables><ModelStructure/></fmiModelDescription>"#;
        let md = parse(xml).unwrap();
        let w = md.find("w").unwrap();
        let items: Vec<(&str, i64)> = w.items.iter().map(|(n, x)| (n.as_str(), *x)).collect();
        assert_eq!(items, [("small", -1), ("big", 3_000_000_000), ("huge", (1 << 62) + 1)]);
        // Carried as i64, its start exact; still an Enumeration of its type.
        assert_eq!((w.var_type, w.ty(), w.start.clone()), (VarType::Int64, Type::Enumeration, Some(StartValue::Int64(3_000_000_000))));
        assert_eq!((w.item_name((1 << 62) + 1), w.item_name(3_000_000_000), w.item_name(3_000_000_001)), (Some("huge"), Some("big"), None));
        // Of the same type at a start within i32: carried as i64 all the same (it may take any item).
        let v = md.find("v").unwrap();
        assert_eq!((v.var_type, v.start.clone()), (VarType::Int64, Some(StartValue::Int64(-1))));
        // Items and start within i32 (2^31 - 1 the largest): the i32 carrier as
        // before, also with a bound beyond (2^31: the values are items).
        let n = md.find("n").unwrap();
        assert_eq!((n.var_type, n.start.clone(), n.item_name(i64::from(i32::MAX))), (VarType::Enumeration, Some(StartValue::Integer(i32::MAX)), Some("b")));
        let m = md.find("m").unwrap();
        assert_eq!((m.var_type, m.start.clone(), m.max), (VarType::Enumeration, Some(StartValue::Integer(1)), Some(2147483648.0)));
    }

    #[test]
    fn fmi3_arrays_are_flattened_row_major_with_their_starts_and_dependencies() {
        // The Reference FMU StateSpace (fmi-schema/tests/data/fmi3, BSD-2-Clause):
        // m = n = r = 3 structural parameters size A (n x n), u (m), y (r).
        let md = parse(include_str!("../../../fmi-schema/tests/data/fmi3/StateSpace.xml")).unwrap();
        let a = md.array("A").unwrap();
        assert_eq!(a.shape, vec![3, 3]);
        let names: Vec<&str> = a.elements.iter().map(|&i| md.variables[i].name.as_str()).collect();
        assert_eq!(names[..4], ["A[1,1]", "A[1,2]", "A[1,3]", "A[2,1]"]);
        // start="1 0 0 0 1 0 0 0 1", row-major: the identity.
        let starts: Vec<_> = a.elements.iter().map(|&i| md.variables[i].start.clone().unwrap()).collect();
        assert_eq!(starts[0], StartValue::Real(1.0));
        assert_eq!(starts[1], StartValue::Real(0.0));
        assert_eq!(starts[4], StartValue::Real(1.0));
        let u2 = md.find("u[2]").unwrap();
        assert_eq!(u2.start, Some(StartValue::Real(2.0)));
        assert_eq!(u2.element, Some(ArrayElement { offset: 1, len: 3 }));
        // Its reference is the array's own value reference (u: 9 in the file) and the offset.
        assert_eq!(u2.var_ref(), VarRef { vr: 9, element: Some(1) });
        assert_eq!(u2.var_ref().to_string(), "vr 9 [1]");
        // Every value reference of the view is one the file declares, and the
        // references are distinct: A (vr 11), u (9), y (10), x (12) and their elements.
        let declared: Vec<u32> = match &md.schema {
            Schema::Fmi3(s) => s.model_variables.iter().map(|v| v.value_reference).collect(),
            Schema::Fmi2(_) => unreachable!(),
        };
        assert!(md.variables.iter().all(|v| declared.contains(&v.vr)));
        let mut refs: Vec<VarRef> = md.variables.iter().map(Variable::var_ref).collect();
        let n = refs.len();
        refs.sort();
        refs.dedup();
        assert_eq!(refs.len(), n);
        let a22 = md.find("A[2,2]").unwrap();
        assert_eq!((a22.var_ref(), a22.element), (VarRef { vr: 4, element: Some(4) }, Some(ArrayElement { offset: 4, len: 9 })));
        // <Output valueReference="10"/> without dependencies: every element may depend on everything.
        assert_eq!(md.find("y[3]").unwrap().dependencies, None);
        // Structural parameters are left out, saying why.
        assert!(md.find("m").is_none());
        assert!(md.why_missing("m").contains("structural parameter, fixed at its start value 3"), "{}", md.why_missing("m"));
        assert!(md.why_missing("A").contains("array of shape [3, 3]"));
        assert_eq!(element_names("z", &[2, 1, 2]), ["z[1,1,1]", "z[1,1,2]", "z[2,1,1]", "z[2,1,2]"]);
    }
}
