//! A scenario resolved against its FMUs: every name turned into a value
//! reference, every rule of `cosim check` verified, and the complete plan of
//! the run: which values the algorithm reads and sets at each communication
//! point, each connection's tolerance and extrapolation (or coupled-force
//! hold), the order of the units and the algebraic loops ([`Ordering`]).
//! `cosim check` prints that plan ([`System::describe`]).
//!
//! Rules checked (each error names the file, line and variable): FMUs open and
//! load; variables exist; connections go from an output to an input of the
//! same type (Reals with equal declared units, Enumerations of the same type,
//! also Enumeration -> Integer) or widen it without loss (FMI 3.0: `Int32` ->
//! `Int64`, `UInt32` -> `UInt64`, `Float32` -> `Float64`, ...: `connectable`);
//! no input has two sources; settings name a parameter or input of a
//! compatible type (an Enumeration also by item name; 64-bit integers exact,
//! in the type's range; a Binary as hex text); unconnected inputs have a start
//! value; recorded patterns match something; each `[[coupling]]`
//! names two declared units, the force unit provides directional derivatives,
//! the two are connected both ways, and every `<F_in>__d_<k>` input of the
//! motion unit for a (force, kinematic) connection pair is a Real input that is
//! neither connected nor set, with at least one such pair.
//!
//! Here the plan's types and `describe`; [`System::build`] runs the passes of
//! `build.rs` in order, with the checks of `settings.rs` (a unit's settings
//! and interface), `connections.rs` (array expansion, the connection rules,
//! unconnected inputs) and `couplings.rs` (`[[coupling]]`), and the unit order
//! of `ordering.rs`.
//!
//! Architecture invariant: loads FMUs but never instantiates them.

mod build;
mod connections;
mod couplings;
mod ordering;
mod settings;

use crate::coupling::CouplingPlan;
use crate::fmi::md::{StartValue, VarRef, VarType};
use crate::fmi::Fmu;
use crate::scenario::Scenario;
use std::collections::HashMap;
use std::sync::Arc;

/// A typed value to set before initialization: a start value's variants
/// (`Real` for `fmi2SetReal`, `Integer` for Integers and Enumerations,
/// `Int64` / `UInt64` / `Binary` for the FMI 3.0 types, `Boolean`, `String`).
pub type Value = StartValue;

/// An input of a unit fed by a connection.
#[derive(Clone, Debug)]
pub struct InputPlan {
    /// The input in its unit (its value reference and, for an array element, its offset).
    pub vr: VarRef,
    /// Its variable name.
    pub name: String,
    /// Source: unit index and index into that unit's `outputs`.
    pub src_unit: usize,
    /// Index into the source unit's [`UnitPlan::outputs`].
    pub src_out: usize,
    /// Absolute tolerance of this connection's defect in the error estimate
    /// (`atol`, or the most specific `[algorithm.atol_for]` pattern matching the
    /// source output; 0 without error control).
    pub atol: f64,
    /// A coupled force of a `[[coupling]]` ([`crate::coupling`]): it gets the
    /// extrapolated force minus the part the motion unit's linearisation
    /// accounts for, instead of the plain extrapolation.
    pub hold: bool,
    /// The input's type (what sets it: `fmi2SetReal`, `fmi2SetInteger` for
    /// Integer and Enumeration, `fmi2SetBoolean`, `fmi2SetString`).
    pub var_type: VarType,
    /// A discrete signal (source or input not a continuous Real,
    /// [`crate::fmi::Variable::is_discrete`]): held over a step, never
    /// extrapolated, not in the error estimate.
    pub discrete: bool,
    /// The unit takes this input's derivatives over a step (FMI 2.0
    /// `canInterpolateInputs`, a model-exchange unit's wrapper, an FMI 3.0 input
    /// declared `intermediateUpdate`); else it gets the midpoint value.
    pub interpolated: bool,
}

/// Value references of one FMI type and the positions (in a unit's `outputs`
/// or `inputs`) their values belong to.
#[derive(Clone, Debug, Default)]
pub struct Group {
    /// The variables, in call order.
    pub vrs: Vec<VarRef>,
    /// For each, its position in the unit's `outputs` or `inputs`.
    pub at: Vec<usize>,
}

/// A unit's outputs or inputs by the `fmi2Get*`/`fmi2Set*` function that
/// reads or sets them (Enumerations with the Integers).
#[derive(Clone, Debug, Default)]
pub struct ByType {
    /// Read or set with `fmi2GetReal` / `fmi2SetReal`.
    pub real: Group,
    /// `fmi2GetInteger` / `fmi2SetInteger` (Integers and Enumerations).
    pub integer: Group,
    /// `fmi2GetBoolean` / `fmi2SetBoolean`.
    pub boolean: Group,
    /// `fmi2GetString` / `fmi2SetString`.
    pub string: Group,
    /// `fmi3GetInt64` / `fmi3SetInt64` (FMI 3.0 `Int64` and `UInt32`).
    pub int64: Group,
    /// `fmi3GetUInt64` / `fmi3SetUInt64`.
    pub uint64: Group,
    /// `fmi3GetBinary` / `fmi3SetBinary`.
    pub binary: Group,
}

impl ByType {
    fn new(types: impl Iterator<Item = (VarRef, VarType)>) -> ByType {
        let mut g = ByType::default();
        for (k, (vr, t)) in types.enumerate() {
            let group = match t {
                VarType::Real => &mut g.real,
                VarType::Integer | VarType::Enumeration => &mut g.integer,
                VarType::Boolean => &mut g.boolean,
                VarType::String => &mut g.string,
                VarType::Int64 => &mut g.int64,
                VarType::UInt64 => &mut g.uint64,
                VarType::Binary => &mut g.binary,
            };
            group.vrs.push(vr);
            group.at.push(k);
        }
        g
    }

    /// The values whose index `k` (`Group::at`) `keep` accepts, in their groups and
    /// order, with their indices kept.
    pub fn subset(&self, keep: impl Fn(usize) -> bool) -> ByType {
        let part = |g: &Group| {
            let mut p = Group::default();
            for (&vr, &k) in g.vrs.iter().zip(&g.at) {
                if keep(k) {
                    p.vrs.push(vr);
                    p.at.push(k);
                }
            }
            p
        };
        ByType {
            real: part(&self.real),
            integer: part(&self.integer),
            boolean: part(&self.boolean),
            string: part(&self.string),
            int64: part(&self.int64),
            uint64: part(&self.uint64),
            binary: part(&self.binary),
        }
    }

    /// Whether every value is a Real (then one `fmi2GetReal`/`fmi2SetReal` of all, in order).
    pub fn only_real(&self) -> bool {
        self.integer.vrs.is_empty()
            && self.boolean.vrs.is_empty()
            && self.string.vrs.is_empty()
            && self.int64.vrs.is_empty()
            && self.uint64.vrs.is_empty()
            && self.binary.vrs.is_empty()
    }
}

/// What the algorithm does with one unit.
#[derive(Clone, Debug)]
pub struct UnitPlan {
    /// Instance name (`[[unit]] name`).
    pub name: String,
    /// The opened FMU (shared by the instances of one FMU; loaded in this process unless the unit is isolated).
    pub fmu: Arc<Fmu>,
    /// Parameter and start values set before initialization: variable, its name, value.
    pub settings: Vec<(VarRef, String, Value)>,
    /// Variables read at each communication point (every type; the values of
    /// all but Strings are kept as `f64`: Integers and Enumerations exactly,
    /// Booleans as 0/1).
    pub outputs: Vec<VarRef>,
    /// Variable names of [`UnitPlan::outputs`].
    pub output_names: Vec<String>,
    /// FMI type of each of [`UnitPlan::outputs`].
    pub output_types: Vec<VarType>,
    /// `outputs` by type, for the reads.
    pub output_groups: ByType,
    /// `inputs` by type, for the sets.
    pub input_groups: ByType,
    /// For each of `outputs`: whether it depends directly on a connected input.
    pub output_feedthrough: Vec<bool>,
    /// Whether a read (recorded) variable is one of the unit's connected
    /// inputs: then the unit is read again after its inputs are set at a
    /// communication point, so that the column shows the value set there.
    pub reads_connected_input: bool,
    /// Its connected inputs.
    pub inputs: Vec<InputPlan>,
    /// `canInterpolateInputs`: it gets input derivatives instead of midpoint values.
    pub can_interpolate: bool,
    /// `canGetAndSetFMUstate`: its state can be saved for a rejected step (if any unit lacks it,
    /// error control is off and the run uses the fixed `step`).
    pub can_roll_back: bool,
    /// Index into `outputs` of its friction power output (`[engine] power_loss`).
    pub power_loss: Option<usize>,
    /// Hosted in a `cosim-host` child process (`isolate`, `timeout_s`, `--isolate-all`).
    pub isolate: bool,
    /// The longest one call on the isolated unit may take, s (`timeout_s`).
    pub timeout_s: Option<f64>,
    /// A model-exchange unit's solver and tolerances (`None`: a co-simulation unit).
    pub model_exchange: Option<crate::fmi::me::MeSettings>,
}

impl UnitPlan {
    /// Whether any read output depends directly on a connected input.
    pub fn has_feedthrough(&self) -> bool {
        self.output_feedthrough.iter().any(|&f| f)
    }
}

/// A resolved scenario.
#[derive(Clone, Debug)]
pub struct System {
    /// The scenario it was built from.
    pub scenario: Scenario,
    /// One plan per `[[unit]]`, in scenario order (the unit index used everywhere).
    pub units: Vec<UnitPlan>,
    /// Recorded columns: (unit, index into outputs), with names `instance.variable`.
    pub columns: Vec<(usize, usize)>,
    /// `instance.variable` of each column, the CSV header after `time`.
    pub column_names: Vec<String>,
    /// The type of each column (how `results.csv` writes it).
    pub column_types: Vec<VarType>,
    /// The scenario's cycle variable (`cycle_variable`: counts `cycles`, and
    /// gives `failure.cycle_angle_deg`): (unit, output index).
    pub cycle_variable: Option<(usize, usize)>,
    /// Adaptive settling (`settle_signals`): (unit, output index) per signal.
    pub settle_signals: Vec<(usize, usize)>,
    /// Adaptive settling's energy criterion (`settle_energy`): the kinetic energy
    /// and the cumulative work as (unit, output index).
    pub settle_energy: Option<[(usize, usize); 2]>,
    /// Warnings found while building (from the model descriptions and the checks), for stderr and `summary.json`.
    pub warnings: Vec<String>,
    /// Interface-Jacobian couplings (`[[coupling]]`), in scenario order.
    pub couplings: Vec<CouplingPlan>,
    /// In which order the units are visited at a communication point.
    pub ordering: Ordering,
}

/// In which order the algorithm visits the units: derived from the
/// connections and the declared direct feedthrough (`Ordering::plan`).
#[derive(Clone, Debug)]
pub struct Ordering {
    /// Units with connected inputs, in the order of direct feedthrough (a unit
    /// after the units whose feedthrough outputs it reads): at every
    /// communication point each gets its inputs set and, if it feeds through,
    /// its outputs read again in this order.
    pub propagation: Vec<usize>,
    /// Whether direct feedthrough forms a cycle (an algebraic loop, iterated
    /// as a fixed point).
    pub has_loops: bool,
    /// The algebraic loops: the units of each cycle of direct feedthrough.
    pub loops: Vec<Vec<usize>>,
    /// Per unit: its outputs need not be read before the inputs are set,
    /// because the propagation reads them all right after (without algebraic
    /// loops: a unit with inputs whose every connected output feeds through).
    pub read_after_inputs: Vec<bool>,
    /// Gauss-Seidel order: data flow; in a loop, units without feedthrough first.
    pub gauss_seidel: Vec<usize>,
    /// `propagation` in levels that may run concurrently (`threads > 1`,
    /// without algebraic loops): no unit of a level reads an output another
    /// unit of the same level rewrites in the propagation, so running a level
    /// at once gives the serial order's values. Each level keeps the
    /// propagation order; the levels in turn are that order's units, regrouped.
    pub levels: Vec<Vec<usize>>,
}

/// Whether `text` matches `pattern`, in which `*` matches any run of characters (the
/// `[algorithm.atol_for]` and `record` patterns).
pub(crate) fn glob(pattern: &str, text: &str) -> bool {
    // `*` matches any run of characters; everything else literally.
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == text;
    }
    let mut pos = 0;
    for (i, part) in parts.iter().enumerate() {
        if i == 0 {
            if !text.starts_with(part) {
                return false;
            }
            pos = part.len();
        } else if i == parts.len() - 1 {
            return text.len() >= pos + part.len() && text[pos..].ends_with(part);
        } else if let Some(k) = text[pos..].find(part) {
            pos += k + part.len();
        } else {
            return false;
        }
    }
    true
}

impl System {
    /// The value of a start attribute, for `inspect`.
    pub fn fmt_start(s: &Option<StartValue>) -> String {
        s.as_ref().map(|v| v.to_string()).unwrap_or_default()
    }

    /// The plan of the run as `cosim check` prints it: the algorithm, the
    /// order of the units, the algebraic loops, the couplings, and per
    /// connection its tolerance and what the receiving unit gets.
    pub fn describe(&self) -> String {
        use std::fmt::Write;
        let alg = &self.scenario.algorithm;
        let name = |u: usize| self.units[u].name.as_str();
        let names = |v: &[usize]| {
            if v.is_empty() {
                "none".to_string()
            } else {
                v.iter().map(|&u| name(u)).collect::<Vec<_>>().join(", ")
            }
        };
        let kind = match alg.kind {
            crate::scenario::Kind::Jacobi if alg.threads > 1 => format!("Jacobi on {} threads", alg.threads),
            crate::scenario::Kind::Jacobi => "Jacobi".to_string(),
            crate::scenario::Kind::GaussSeidel => "Gauss-Seidel".to_string(),
        };
        let mut s = String::new();
        let _ = write!(s, "algorithm: {kind}, extrapolation order {}, ", alg.extrapolation);
        let _ = match &alg.control {
            Some(c) => writeln!(
                s,
                "error control rtol {:e}, {} norm, step {} s in [{}, {}] s",
                c.rtol,
                match c.norm {
                    crate::scenario::Norm::Rms => "rms",
                    crate::scenario::Norm::Max => "max",
                },
                alg.step,
                alg.min_step,
                alg.max_step
            ),
            None => writeln!(s, "fixed step {} s", alg.step),
        };
        let o = &self.ordering;
        let after: Vec<String> = o
            .propagation
            .iter()
            .map(|&u| {
                let p = &self.units[u];
                match (p.has_feedthrough(), o.read_after_inputs[u]) {
                    (true, true) => format!("{} (feeds through; read once, after its inputs)", p.name),
                    (true, false) => format!("{} (feeds through)", p.name),
                    (false, _) => p.name.clone(),
                }
            })
            .collect();
        let _ = writeln!(
            s,
            "propagation order: {}",
            if after.is_empty() { "none".to_string() } else { after.join(", ") }
        );
        if o.loops.is_empty() {
            let _ = writeln!(s, "algebraic loops: none");
        } else {
            let loops: Vec<String> = o.loops.iter().map(|l| format!("[{}]", names(l))).collect();
            let _ = writeln!(
                s,
                "algebraic loops: {} (fixed point to init_tolerance {:e}, at most {} iterations)",
                loops.join(", "),
                alg.init_tolerance,
                alg.init_max_iterations
            );
        }
        if alg.kind == crate::scenario::Kind::GaussSeidel {
            let _ = writeln!(s, "Gauss-Seidel order: {}", names(&o.gauss_seidel));
        }
        for c in &self.couplings {
            let partials: Vec<&str> = c.partials.iter().map(|q| q.name.as_str()).collect();
            let _ = writeln!(
                s,
                "coupling: force {} -> motion {}, Jacobian set on {}",
                name(c.force_unit),
                name(c.motion_unit),
                partials.join(", ")
            );
        }
        let isolated: Vec<String> = self
            .units
            .iter()
            .filter(|p| p.isolate)
            .map(|p| match p.timeout_s {
                Some(t) => format!("{} (timeout {t} s per call)", p.name),
                None => p.name.clone(),
            })
            .collect();
        if !isolated.is_empty() {
            let _ = writeln!(s, "isolated (own host process): {}", isolated.join(", "));
        }
        let _ = writeln!(s, "connections:");
        let p_order = alg.extrapolation;
        for (u, p) in self.units.iter().enumerate() {
            for i in &p.inputs {
                let src = &self.units[i.src_unit];
                let stepped_before = alg.kind == crate::scenario::Kind::GaussSeidel
                    && o.gauss_seidel.iter().position(|&x| x == i.src_unit)
                        < o.gauss_seidel.iter().position(|&x| x == u);
                let how = if i.discrete {
                    "discrete: held over the step, not in the error estimate".to_string()
                } else if i.hold && p_order == 0 {
                    "coupled force: zero-order hold + Jacobian".to_string()
                } else if i.hold {
                    format!("coupled force: order {p_order} extrapolation minus the linearised part + Jacobian")
                } else if stepped_before {
                    "linear interpolation to the source's new output (Gauss-Seidel)".to_string()
                } else if p_order == 0 {
                    "held (order 0)".to_string()
                } else {
                    format!("extrapolation order {p_order}")
                };
                // Whether the input moves over the step (else the value at the step start).
                let moving = if i.discrete {
                    false
                } else if i.hold {
                    p_order > 0
                } else {
                    stepped_before || p_order > 0
                };
                let pass = if !moving {
                    ""
                } else if i.interpolated {
                    ", as input derivatives"
                } else {
                    ", midpoint value"
                };
                let ft = if src.output_feedthrough[i.src_out] {
                    "; source feeds through: set again at every communication point"
                } else {
                    ""
                };
                let atol = match &alg.control {
                    Some(_) if i.discrete => "no error test".to_string(),
                    Some(_) => format!("atol {:e}", i.atol),
                    None => "no error test".to_string(),
                };
                let _ = writeln!(
                    s,
                    "  {}.{} -> {}.{}: {atol}; {how}{pass}{ft}",
                    src.name, src.output_names[i.src_out], p.name, i.name
                );
            }
        }
        s
    }
}

/// Each unit's index (its position in the scenario) by its name.
type UnitIndex<'a> = HashMap<&'a str, usize>;

/// `word` with its indefinite article: "a parameter", "an output", "an Integer".
fn a_an(word: impl std::fmt::Display) -> String {
    let w = word.to_string();
    let vowel = w.starts_with(|c: char| "aeiouAEIOU".contains(c));
    format!("{} {w}", if vowel { "an" } else { "a" })
}

/// Variables written by hand for the unit tests of the checks on them
/// (`connections::connectable`, the settings' value checks).
#[cfg(test)]
pub(super) mod test_variables {
    use crate::fmi::md::{Causality, Type, VarType, Variability};
    use crate::fmi::Variable;

    /// A tunable parameter named `name`, carried as `var_type`, of FMI 3.0
    /// type `fmi3` (`None`: an FMI 2.0 variable), no start, range or items.
    pub fn variable(name: &str, var_type: VarType, fmi3: Option<Type>) -> Variable {
        Variable {
            name: name.into(),
            vr: 0,
            causality: Causality::Parameter,
            variability: Variability::Tunable,
            var_type,
            start: None,
            unit: None,
            declared_type: None,
            min: None,
            max: None,
            items: Vec::new(),
            description: String::new(),
            dependencies: None,
            fmi3_type: fmi3,
            display_unit: None,
            element: None,
        }
    }

    /// An FMI 3.0 variable of type `ty` with its carrier (`Float32` and
    /// `Float64` as Real, `Int8`..`Int32` as Integer, `UInt32` and `Int64` as
    /// Int64, as md.rs reads them).
    pub fn fmi3(name: &str, ty: Type) -> Variable {
        let carrier = match ty {
            Type::Float32 | Type::Float64 => VarType::Real,
            Type::Int8 | Type::UInt8 | Type::Int16 | Type::UInt16 | Type::Int32 => VarType::Integer,
            Type::UInt32 | Type::Int64 => VarType::Int64,
            Type::UInt64 => VarType::UInt64,
            Type::Boolean => VarType::Boolean,
            Type::String => VarType::String,
            Type::Binary => VarType::Binary,
            Type::Enumeration => VarType::Enumeration,
            other => panic!("no carrier for {other:?} in these tests"),
        };
        variable(name, carrier, Some(ty))
    }

    /// An FMI 2.0 Enumeration of declared type `ty` with `items`.
    pub fn enumeration(name: &str, ty: &str, items: &[(&str, i32)]) -> Variable {
        Variable {
            declared_type: Some(ty.into()),
            items: items.iter().map(|&(n, x)| (n.to_string(), i64::from(x))).collect(),
            ..variable(name, VarType::Enumeration, None)
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn articles_follow_the_word() {
        use crate::fmi::md::Causality;
        assert_eq!(super::a_an(Causality::Output), "an output");
        assert_eq!(super::a_an(Causality::Input), "an input");
        assert_eq!(super::a_an(Causality::Local), "a local");
        assert_eq!(super::a_an(super::VarType::Integer), "an Integer");
        assert_eq!(super::a_an(super::VarType::Real), "a Real");
    }

    #[test]
    fn only_a_group_of_reals_alone_is_only_real() {
        // One fmi2GetReal of everything is right only when no value is of
        // another type: a Real beside one value of each other type is not.
        let vr = || super::VarRef::scalar(1);
        assert!(super::ByType::new([(vr(), super::VarType::Real)].into_iter()).only_real());
        for t in [super::VarType::Integer, super::VarType::Enumeration, super::VarType::Boolean, super::VarType::String, super::VarType::Int64, super::VarType::UInt64, super::VarType::Binary] {
            assert!(!super::ByType::new([(vr(), super::VarType::Real), (vr(), t)].into_iter()).only_real(), "a Real and a {t:?}");
        }
    }

    #[test]
    fn glob_matches_stars() {
        assert!(super::glob("crank.*", "crank.theta"));
        assert!(!super::glob("crank.*", "cranks.theta"));
        assert!(super::glob("*.fx", "bearing_rear.fx"));
        assert!(super::glob("b*_rear.f*", "bearing_rear.fx"));
        assert!(!super::glob("*.fx", "bearing_rear.fy"));
        // A part between two stars is looked for after the part before it:
        // "*x*x" needs two x's, the last at the end (by the definition of `*`).
        assert!(super::glob("*x*x", "xax"));
        assert!(!super::glob("*x*x", "ax"));
        assert!(!super::glob("a*b*c", "acbc_"));
        assert!(super::glob("a*b*c", "axbyc"));
    }
}
