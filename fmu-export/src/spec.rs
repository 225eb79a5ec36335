//! The one declaration of a unit: its variables and its co-simulation capabilities.
//!
//! Both the C ABI (value references, causality checks, start values) and
//! `modelDescription.xml` are derived from a [`ModelSpec`]; nothing else in the
//! crate knows a unit's variables.
//!
//! Architecture invariant: this module is plain data. It never touches FFI types
//! and never does I/O.

/// A value reference. Value references are numbered `0..n` in declaration
/// order, across all types (a `Real` and an `Integer` never share a number).
///
/// `#[repr(transparent)]`: the export layer hands a unit a C array of value
/// references as a `[Vr]` without copying it.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[repr(transparent)]
pub struct Vr(pub u32);

impl Vr {
    /// Position of the variable in the declaration (and in the [`crate::Store`]).
    pub const fn index(self) -> usize {
        self.0 as usize
    }
}

/// FMI 2.0 causality, variability and base type: the schema's enums
/// (`modelDescription.xml` and the C ABI speak the same values).
pub use fmi_schema::fmi2::{Causality, VarType, Variability};

/// The base type of a variable together with its start value (if any).
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    /// A `Real` (`f64`), with its start value if it has one.
    Real(Option<f64>),
    /// An `Integer` (`i32`), with its start value if it has one.
    Integer(Option<i32>),
    /// A `Boolean`, with its start value if it has one.
    Boolean(Option<bool>),
    /// A `String`, with its start value if it has one.
    String(Option<String>),
}

/// One scalar variable. Build it with [`real`], [`integer`], [`boolean`] or
/// [`string`] and the chained setters; defaults: a `local` continuous variable.
#[derive(Clone, Debug)]
pub struct VarSpec {
    /// Variable name in `modelDescription.xml` (unique in the unit).
    pub name: String,
    /// Value reference, the index of the variable in its type's vector of the [`Store`](crate::Store); set by [`declare_variables!`](crate::declare_variables).
    pub vr: Vr,
    /// FMI causality: parameter, input, output or local.
    pub causality: Causality,
    /// FMI variability; `Integer`, `Boolean` and `String` variables default to discrete.
    pub variability: Variability,
    /// Base type and start value.
    pub start: Start,
    /// Unit of measure (SI), written as a `unit` attribute and a `<UnitDefinitions>` entry.
    pub unit: Option<String>,
    /// Text of the `description` attribute.
    pub description: String,
    /// Smallest admissible value (`min` attribute, Real only).
    pub min: Option<f64>,
    /// Largest admissible value (`max` attribute, Real only).
    pub max: Option<f64>,
    /// For outputs: the inputs the output depends on directly (`None` = all
    /// inputs, `Some(vec![])` = none, i.e. no direct feedthrough).
    pub depends_on: Option<Vec<String>>,
}

fn var(name: &str, start: Start) -> VarSpec {
    VarSpec {
        name: name.to_string(),
        vr: Vr(u32::MAX),
        causality: Causality::Local,
        variability: Variability::Continuous,
        start,
        unit: None,
        description: String::new(),
        min: None,
        max: None,
        depends_on: None,
    }
}

/// A `Real` variable named `name`.
pub fn real(name: &str) -> VarSpec {
    var(name, Start::Real(None))
}
/// An `Integer` variable named `name`.
pub fn integer(name: &str) -> VarSpec {
    let mut v = var(name, Start::Integer(None));
    v.variability = Variability::Discrete;
    v
}
/// A `Boolean` variable named `name`.
pub fn boolean(name: &str) -> VarSpec {
    let mut v = var(name, Start::Boolean(None));
    v.variability = Variability::Discrete;
    v
}
/// A `String` variable named `name`.
pub fn string(name: &str) -> VarSpec {
    let mut v = var(name, Start::String(None));
    v.variability = Variability::Discrete;
    v
}

impl VarSpec {
    /// The base type, from [`VarSpec::start`].
    pub fn var_type(&self) -> VarType {
        match self.start {
            Start::Real(_) => VarType::Real,
            Start::Integer(_) => VarType::Integer,
            Start::Boolean(_) => VarType::Boolean,
            Start::String(_) => VarType::String,
        }
    }

    /// A continuous input (FMI requires a start value: give one with `.start(..)`).
    pub fn input(mut self) -> Self {
        self.causality = Causality::Input;
        if self.var_type() == VarType::Real {
            self.variability = Variability::Continuous;
        }
        self
    }
    /// An output, computed by the unit (no start value, `initial="calculated"`).
    pub fn output(mut self) -> Self {
        self.causality = Causality::Output;
        if self.var_type() == VarType::Real {
            self.variability = Variability::Continuous;
        }
        self
    }
    /// A parameter fixed after initialization.
    pub fn parameter(mut self) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self
    }
    /// A parameter that may also change between communication steps.
    pub fn tunable(mut self) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Tunable;
        self
    }
    /// Start value of a `Real`.
    pub fn start(mut self, value: f64) -> Self {
        assert!(matches!(self.start, Start::Real(_)), "{}: start(f64) on a non-Real", self.name);
        self.start = Start::Real(Some(value));
        self
    }
    /// Start value of an `Integer`.
    pub fn start_int(mut self, value: i32) -> Self {
        assert!(matches!(self.start, Start::Integer(_)), "{}: start_int on a non-Integer", self.name);
        self.start = Start::Integer(Some(value));
        self
    }
    /// Start value of a `Boolean`.
    pub fn start_bool(mut self, value: bool) -> Self {
        assert!(matches!(self.start, Start::Boolean(_)), "{}: start_bool on a non-Boolean", self.name);
        self.start = Start::Boolean(Some(value));
        self
    }
    /// Start value of a `String`.
    pub fn start_str(mut self, value: &str) -> Self {
        assert!(matches!(self.start, Start::String(_)), "{}: start_str on a non-String", self.name);
        self.start = Start::String(Some(value.to_string()));
        self
    }
    /// SI unit, as written in `modelDescription.xml` (e.g. `"N"`, `"Pa.s"`).
    pub fn unit(mut self, unit: &str) -> Self {
        self.unit = Some(unit.to_string());
        self
    }
    /// Text of the `description` attribute (what the variable means, with its sign convention).
    pub fn describe(mut self, text: &str) -> Self {
        self.description = text.to_string();
        self
    }
    /// Smallest admissible value; a master should not set less.
    pub fn min(mut self, value: f64) -> Self {
        self.min = Some(value);
        self
    }
    /// Largest admissible value; a master should not set more.
    pub fn max(mut self, value: f64) -> Self {
        self.max = Some(value);
        self
    }
    /// The output depends directly on these inputs only (empty: no direct feedthrough).
    pub fn depends_on(mut self, inputs: &[&str]) -> Self {
        self.depends_on = Some(inputs.iter().map(|s| s.to_string()).collect());
        self
    }
    /// The output does not depend directly on any input (it comes from a state).
    pub fn no_feedthrough(self) -> Self {
        self.depends_on(&[])
    }

    /// Give the variable its value reference; used by [`crate::declare_variables!`].
    pub fn with_vr(mut self, vr: Vr) -> Self {
        self.vr = vr;
        self
    }

    /// Whether a master may set this variable (inputs and parameters).
    pub fn is_settable(&self) -> bool {
        matches!(self.causality, Causality::Input | Causality::Parameter)
    }
}

/// Co-simulation capabilities the unit declares (FMI 2.0 `<CoSimulation>` attributes).
#[derive(Clone, Debug)]
pub struct Capabilities {
    /// `canHandleVariableCommunicationStepSize`: the unit accepts any step size.
    pub can_handle_variable_communication_step_size: bool,
    /// `canGetAndSetFMUstate`: the unit can save and restore its state (needed for rollback).
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`: saved states can be turned into bytes and back.
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`: `fmi2GetDirectionalDerivative` is implemented ([`Unit::directional_derivative`](crate::Unit::directional_derivative)).
    pub provides_directional_derivative: bool,
    /// `canInterpolateInputs`: the unit uses input derivatives over a step ([`Store::input_at`](crate::Store::input_at)).
    pub can_interpolate_inputs: bool,
    /// Highest order of output derivatives `fmi2GetRealOutputDerivatives` returns (0 = none).
    pub max_output_derivative_order: u32,
}

impl Default for Capabilities {
    fn default() -> Self {
        Capabilities {
            can_handle_variable_communication_step_size: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
        }
    }
}

/// The default experiment written into `modelDescription.xml`.
#[derive(Clone, Debug)]
pub struct DefaultExperiment {
    /// `startTime`, s.
    pub start_time: f64,
    /// `stopTime`, s.
    pub stop_time: f64,
    /// `stepSize`, s: the communication step the unit suggests.
    pub step_size: f64,
}

/// Everything the export layer needs to know about a unit.
#[derive(Clone, Debug)]
pub struct ModelSpec {
    /// `modelName` and the `.fmu` file stem.
    pub model_name: String,
    /// The shared-library name: the crate's lib name (`env!("CARGO_CRATE_NAME")`).
    pub model_identifier: String,
    /// Text of the `description` attribute of `<fmiModelDescription>`.
    pub description: String,
    /// `version` attribute of `<fmiModelDescription>` (the unit's version).
    pub version: String,
    /// Co-simulation capabilities.
    pub capabilities: Capabilities,
    /// `<DefaultExperiment>`, if the unit suggests one.
    pub default_experiment: Option<DefaultExperiment>,
    /// All variables, in declaration order.
    pub variables: Vec<VarSpec>,
    /// Test units only: let NaN/inf outputs through instead of refusing them.
    pub allow_non_finite_outputs: bool,
}

impl ModelSpec {
    /// Whether input `v` takes the importer's interpolation over a step: a
    /// continuous Real input of a unit that interpolates inputs (FMI 2.0
    /// `fmi2SetRealInputDerivatives`; FMI 3.0 `intermediateUpdate="true"`,
    /// sampled in intermediate update mode).
    pub fn interpolates(&self, v: &VarSpec) -> bool {
        self.capabilities.can_interpolate_inputs
            && v.causality == Causality::Input
            && v.variability == Variability::Continuous
            && matches!(v.start, Start::Real(_))
    }
}

impl ModelSpec {
    /// A spec with default capabilities. `variables` usually comes from the
    /// function [`crate::declare_variables!`] generates.
    pub fn new(model_name: &str, model_identifier: &str, description: &str, variables: Vec<VarSpec>) -> Self {
        ModelSpec {
            model_name: model_name.to_string(),
            model_identifier: model_identifier.to_string(),
            description: description.to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            capabilities: Capabilities::default(),
            default_experiment: None,
            variables,
            allow_non_finite_outputs: false,
        }
    }

    /// The variable with value reference `vr`, if any.
    pub fn var(&self, vr: Vr) -> Option<&VarSpec> {
        self.variables.get(vr.index())
    }

    /// The variable named `name`, if any.
    pub fn find(&self, name: &str) -> Option<&VarSpec> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Check the declaration is coherent: value references `0..n` in order,
    /// unique names, start values where FMI requires them and none where it
    /// forbids them, dependencies that name inputs. Called by the XML writer
    /// and at instantiation, and by each unit's tests through
    /// [`crate::testing::check_spec`].
    pub fn validate(&self) -> Result<(), String> {
        let mut names = std::collections::HashSet::new();
        for (i, v) in self.variables.iter().enumerate() {
            if v.vr.index() != i {
                return Err(format!("variable `{}` has value reference {} but is declared at position {i}", v.name, v.vr.0));
            }
            if !names.insert(v.name.as_str()) {
                return Err(format!("variable `{}` is declared twice", v.name));
            }
            let has_start = match &v.start {
                Start::Real(s) => s.is_some(),
                Start::Integer(s) => s.is_some(),
                Start::Boolean(s) => s.is_some(),
                Start::String(s) => s.is_some(),
            };
            match v.causality {
                Causality::Independent => {
                    return Err(format!("`{}`: an independent variable is not exported (the FMU's time is the communication time)", v.name));
                }
                Causality::Input | Causality::Parameter if !has_start => {
                    return Err(format!("{} `{}` needs a start value", v.causality.as_str(), v.name));
                }
                Causality::Output | Causality::CalculatedParameter if has_start => {
                    return Err(format!("{} `{}` is calculated and must not have a start value", v.causality.as_str(), v.name));
                }
                _ => {}
            }
            if v.var_type() != VarType::Real && v.variability == Variability::Continuous {
                return Err(format!("`{}`: only Real variables can be continuous", v.name));
            }
            if let Some(deps) = &v.depends_on {
                if v.causality != Causality::Output {
                    return Err(format!("`{}`: only outputs have dependencies", v.name));
                }
                for d in deps {
                    match self.find(d) {
                        Some(dv) if dv.causality == Causality::Input => {}
                        _ => return Err(format!("output `{}` depends on `{d}`, which is not an input", v.name)),
                    }
                }
            }
            if let (Some(lo), Some(hi)) = (v.min, v.max) {
                if lo > hi {
                    return Err(format!("`{}`: min {lo} > max {hi}", v.name));
                }
            }
            if let Start::Real(Some(s)) = v.start {
                if v.min.is_some_and(|lo| s < lo) || v.max.is_some_and(|hi| s > hi) {
                    return Err(format!("`{}`: start {s} outside [min, max]", v.name));
                }
            }
        }
        Ok(())
    }
}

/// Declare a unit's variables once: one `pub const NAME: Vr` per variable,
/// numbered in order, and a function returning the `Vec<VarSpec>`.
///
/// ```
/// use fmu_export::{declare_variables, real};
/// declare_variables! {
///     fn variables;
///     THETA = real("theta").input().start(0.0).unit("rad").describe("crank angle");
///     P_GAS = real("p_gas").output().unit("Pa").describe("cylinder pressure");
/// }
/// assert_eq!(P_GAS.0, 1);
/// assert_eq!(variables()[1].name, "p_gas");
/// ```
///
/// An entry `NAME: Group = expr;` declares a group of variables in place (a
/// parameter set several units share): `Group` has `pub const WIDTH: u32` and
/// `pub const fn at(first: u32) -> Group` (its value references from
/// `first` on), `expr` is its `Vec<VarSpec>` in that order; they take the
/// next `WIDTH` value references and `const NAME: Group` holds them.
///
/// ```
/// use fmu_export::{declare_variables, real, Vr};
/// /// Parameters `a`, `b`.
/// pub struct Pair { pub a: Vr, pub b: Vr }
/// impl Pair {
///     pub const WIDTH: u32 = 2;
///     pub const fn at(first: u32) -> Self { Pair { a: Vr(first), b: Vr(first + 1) } }
/// }
/// declare_variables! {
///     fn variables;
///     X = real("x").input().start(0.0);
///     PAIR: Pair = vec![real("a").parameter().start(1.0), real("b").parameter().start(2.0)];
///     Y = real("y").output();
/// }
/// assert_eq!((PAIR.a.0, PAIR.b.0, Y.0), (1, 2, 3));
/// assert_eq!(variables()[2].name, "b");
/// ```
#[macro_export]
macro_rules! declare_variables {
    ($vis:vis fn $fname:ident; $( $(#[$meta:meta])* $name:ident $(: $group:ty)? = $decl:expr; )*) => {
        // The enum numbers the entries 0, 1, 2, ... in declaration order (no
        // macro recursion, so any number of entries works); an entry's first
        // value reference is the sum of the widths of the entries before it.
        #[allow(non_camel_case_types, dead_code, clippy::upper_case_acronyms)]
        #[repr(u32)]
        enum __DeclaredVariable { $( $name ),* }
        const __WIDTHS: &[u32] = &[ $( $crate::__entry_width!($($group)?) ),* ];
        #[allow(dead_code)]
        const fn __first_vr(entry: u32) -> u32 {
            let (mut i, mut vr) = (0, 0);
            while i < entry as usize {
                vr += __WIDTHS[i];
                i += 1;
            }
            vr
        }
        $(
            $(#[$meta])*
            #[doc = concat!("\n\nValue reference(s) of the declaration `", stringify!($decl), "`.")]
            #[allow(dead_code)]
            pub const $name: $crate::__entry_type!($($group)?) = $crate::__entry_value!(__first_vr(__DeclaredVariable::$name as u32) $(, $group)?);
        )*
        /// The unit's variable declarations, in value-reference order.
        $vis fn $fname() -> ::std::vec::Vec<$crate::VarSpec> {
            let mut vars = ::std::vec::Vec::new();
            $( $crate::__entry_push!(vars, __first_vr(__DeclaredVariable::$name as u32), $decl $(, $group)?); )*
            vars
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __entry_width {
    () => {
        1
    };
    ($group:ty) => {
        <$group>::WIDTH
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __entry_type {
    () => { $crate::Vr };
    ($group:ty) => { $group };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __entry_value {
    ($first:expr) => {
        $crate::Vr($first)
    };
    ($first:expr, $group:ty) => {
        <$group>::at($first)
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __entry_push {
    ($vars:ident, $first:expr, $decl:expr) => {
        $vars.push(($decl).with_vr($crate::Vr($first)))
    };
    ($vars:ident, $first:expr, $decl:expr, $group:ty) => {{
        let group: ::std::vec::Vec<$crate::VarSpec> = $decl;
        assert_eq!(group.len(), <$group>::WIDTH as usize, "group {} declares a wrong number of variables", stringify!($group));
        let first = $first;
        for (k, v) in group.into_iter().enumerate() {
            $vars.push(v.with_vr($crate::Vr(first + k as u32)));
        }
    }};
}
