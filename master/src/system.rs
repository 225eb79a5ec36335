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
//! Architecture invariant: loads FMUs but never instantiates them.

use crate::coupling::{partial_name, CoupledForce, CouplingPlan, Partial};
use crate::fmi::md::{Causality, StartValue, VarType, Variability};
use crate::fmi::Fmu;
use crate::scenario::{Scenario, ScenarioError, Stop};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A typed value to set before initialization.
#[derive(Clone, Debug)]
pub enum Value {
    /// For a `Real` variable (`fmi2SetReal`).
    Real(f64),
    /// For an `Integer` or `Enumeration` variable.
    Integer(i32),
    /// For an FMI 3.0 `Int64` or `UInt32` variable (`fmi3SetInt64` / `fmi3SetUInt32`).
    Int64(i64),
    /// For an FMI 3.0 `UInt64` variable.
    UInt64(u64),
    /// For a `Boolean` variable.
    Boolean(bool),
    /// For a `String` variable.
    String(String),
    /// For an FMI 3.0 `Binary` variable.
    Binary(Vec<u8>),
}

/// An input of a unit fed by a connection.
#[derive(Clone, Debug)]
pub struct InputPlan {
    /// Value reference of the input in its unit.
    pub vr: u32,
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
    /// The value references, in call order.
    pub vrs: Vec<u32>,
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
    fn new(types: impl Iterator<Item = (u32, VarType)>) -> ByType {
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
    /// Parameter and start values set before initialization: value reference, variable name, value.
    pub settings: Vec<(u32, String, Value)>,
    /// Variables read at each communication point (every type; the values of
    /// all but Strings are kept as `f64`: Integers and Enumerations exactly,
    /// Booleans as 0/1).
    pub outputs: Vec<u32>,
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

/// A String setting that names a file relative to the scenario's folder
/// `dir` (e.g. a table file) becomes that file's absolute path, so units find
/// it whatever the working directory. Other strings pass unchanged.
fn resolve_file_value(dir: &Path, value: &str) -> String {
    let p = Path::new(value);
    if value.is_empty() || p.is_absolute() {
        return value.to_string();
    }
    let candidate = dir.join(p);
    match candidate.canonicalize() {
        Ok(abs) if abs.is_file() => abs.display().to_string(),
        _ => value.to_string(),
    }
}

/// Whether unit `u` runs the FMU's model-exchange interface, and its solver settings:
/// `kind = "model-exchange"`, or no `kind` and no `<CoSimulation>`.
fn model_exchange_settings(u: &crate::scenario::UnitDecl, fmu: &Fmu) -> Result<Option<crate::fmi::me::MeSettings>, String> {
    use crate::scenario::Interface;
    let md = &fmu.md;
    let (me, options) = match &u.interface {
        Interface::ModelExchange(o) => {
            if md.model_exchange.is_none() {
                return Err(format!("unit `{}`: kind = \"model-exchange\" but {} has no <ModelExchange> interface", u.name, fmu.label()));
            }
            (true, *o)
        }
        Interface::CoSimulation => {
            if !md.has_co_simulation {
                return Err(format!("unit `{}`: kind = \"co-simulation\" but {} has model exchange only (remove `kind`)", u.name, fmu.label()));
            }
            (false, Default::default())
        }
        Interface::FmuDefault(o) => (!md.has_co_simulation, *o),
    };
    if !me {
        if options.any() {
            return Err(format!(
                "unit `{}`: solver, rtol and atol are settings of a model-exchange unit; {} runs as co-simulation (add kind = \"model-exchange\")",
                u.name,
                fmu.label()
            ));
        }
        return Ok(None);
    }
    if let (true, Some(m)) = (md.has_co_simulation, &md.model_exchange) {
        if m.caps.model_identifier != md.co_simulation.model_identifier {
            return Err(format!(
                "unit `{}`: the model-exchange interface of {} is another library (`{}`) than its co-simulation one (`{}`); this master loads one library per FMU",
                u.name,
                fmu.label(),
                m.caps.model_identifier,
                md.co_simulation.model_identifier
            ));
        }
    }
    Ok(Some(crate::fmi::me::MeSettings {
        method: options.solver.unwrap_or(crate::me::Method::Bdf),
        rtol: options.rtol.unwrap_or(1e-6),
        atol: options.atol.unwrap_or(crate::me::ATOL_PER_RTOL * options.rtol.unwrap_or(1e-6)),
    }))
}

impl System {
    /// Open the FMUs and check the scenario against them.
    pub fn build(scenario: Scenario) -> Result<System, ScenarioError> {
        scenario.check_bounds()?;
        let err = |at: &crate::scenario::Origin, message: String| at.error(message);
        let mut warnings = Vec::new();
        // An isolated unit's FMU is only opened (its description read): its
        // library is loaded in the unit's host process, never in this one.
        let mut loaded: HashMap<(PathBuf, bool), Arc<Fmu>> = HashMap::new();
        let mut units: Vec<UnitPlan> = Vec::new();
        for u in &scenario.units {
            let key = (u.fmu.canonicalize().unwrap_or(u.fmu.clone()), u.hosting.isolated());
            let fmu = match loaded.get(&key) {
                Some(f) => f.clone(),
                None => {
                    let f = if u.hosting.isolated() { Fmu::open(&u.fmu) } else { Fmu::load(&u.fmu) }
                        .map_err(|e| u.origin.error(format!("unit `{}`: {e}", u.name)))?;
                    if !loaded.keys().any(|(p, _)| *p == key.0) {
                        for w in &f.md.warnings {
                            warnings.push(format!("{}: {w}", u.fmu.display()));
                        }
                    }
                    loaded.insert(key, f.clone());
                    f
                }
            };
            let mut settings = Vec::new();
            for s in &u.settings {
                let v = fmu.md.find(&s.variable).ok_or_else(|| {
                    s.origin.error(format!(
                        "unit `{}` ({}) has no variable `{}`{}",
                        u.name,
                        fmu.label(),
                        s.variable,
                        fmu.md.why_missing(&s.variable)
                    ))
                })?;
                let bad = |m: String| s.origin.error(m);
                if !matches!(v.causality, Causality::Parameter | Causality::Input) {
                    return Err(bad(format!(
                        "`{}.{}` is {} and cannot be set (only parameters and inputs)",
                        u.name, s.variable, a_an(v.causality)
                    )));
                }
                if v.variability == Variability::Constant {
                    return Err(bad(format!(
                        "`{}.{}` is a constant and cannot be set",
                        u.name, s.variable
                    )));
                }
                let value = match (v.var_type, &s.value) {
                    (VarType::Real, toml::Value::Float(x)) => Value::Real(*x),
                    (VarType::Real, toml::Value::Integer(x)) => Value::Real(*x as f64),
                    (VarType::Integer | VarType::Enumeration, toml::Value::Integer(x))
                        if i32::try_from(*x).is_ok() =>
                    {
                        Value::Integer(*x as i32)
                    }
                    (VarType::Enumeration, toml::Value::String(name)) => match v.items.iter().find(|(n, _)| n == name) {
                        Some((_, x)) => Value::Integer(*x),
                        None => return Err(bad(enum_value_error(&u.name, v, &format!("`{name}`")))),
                    },
                    (VarType::Boolean, toml::Value::Boolean(b)) => Value::Boolean(*b),
                    (VarType::String, toml::Value::String(x)) => {
                        Value::String(resolve_file_value(&scenario.dir, x))
                    }
                    (VarType::Int64 | VarType::UInt64 | VarType::Binary, val) => {
                        wide_value(v, val).map_err(|why| bad(format!("`{}.{}` is {} but the value `{val}` is not: {why}", u.name, s.variable, v.type_name())))?
                    }
                    (t, val) => {
                        return Err(bad(format!(
                            "`{}.{}` is {t} but the value `{val}` is not",
                            u.name, s.variable
                        )))
                    }
                };
                admissible(&u.name, v, &value).map_err(bad)?;
                settings.push((v.vr, s.variable.clone(), value));
            }
            let model_exchange = model_exchange_settings(u, &fmu).map_err(|m| u.origin.error(m))?;
            units.push(UnitPlan {
                name: u.name.clone(),
                isolate: u.hosting.isolated(),
                timeout_s: u.hosting.timeout_s(),
                // The wrapper of a model-exchange unit takes input derivatives and keeps
                // its solver's state with the FMU's (crate::fmi::me).
                can_interpolate: model_exchange.is_some() || fmu.can_interpolate_inputs(),
                can_roll_back: if model_exchange.is_some() { fmu.me_can_roll_back() } else { fmu.can_roll_back() },
                model_exchange,
                fmu,
                settings,
                outputs: Vec::new(),
                output_names: Vec::new(),
                output_types: Vec::new(),
                output_groups: ByType::default(),
                input_groups: ByType::default(),
                output_feedthrough: Vec::new(),
                reads_connected_input: false,
                inputs: Vec::new(),
                power_loss: None,
            });
        }
        let index: HashMap<&str, usize> = scenario
            .units
            .iter()
            .enumerate()
            .map(|(i, u)| (u.name.as_str(), i))
            .collect();

        fn read_index(p: &mut UnitPlan, vr: u32, name: &str, ty: VarType) -> usize {
            // A value reference may alias variables of different types (FMI 2.0.4
            // section 2.2.7): the type is part of the key.
            if let Some(i) = (0..p.outputs.len()).find(|&i| p.outputs[i] == vr && p.output_types[i] == ty) {
                return i;
            }
            p.outputs.push(vr);
            p.output_names.push(name.to_string());
            p.output_types.push(ty);
            p.outputs.len() - 1
        }

        // Connections; one between whole FMI 3.0 arrays of the same shape is one per element.
        let mut connections = Vec::with_capacity(scenario.connections.len());
        for c in &scenario.connections {
            let array = |(inst, var): &(String, String)| {
                let ui = *index.get(inst.as_str())?;
                let md = &units[ui].fmu.md;
                md.find(var).is_none().then(|| md.array(var)).flatten().map(|a| {
                    (a.shape.clone(), a.elements.iter().map(|&i| md.variables[i].name.clone()).collect::<Vec<_>>())
                })
            };
            match (array(&c.from), array(&c.to)) {
                (None, None) => connections.push(c.clone()),
                (Some((fs, fe)), Some((ts, te))) if fs == ts => {
                    for (f, t) in fe.into_iter().zip(te) {
                        connections.push(crate::scenario::ConnectionDecl { from: (c.from.0.clone(), f), to: (c.to.0.clone(), t), origin: c.origin.clone() });
                    }
                }
                (Some((fs, _)), Some((ts, _))) => {
                    return Err(c.origin.error(format!(
                        "`{}.{}` is an array of shape {fs:?} but `{}.{}` has shape {ts:?}; whole arrays connect only at the same shape (or connect elements, `{}.{}[1]`)",
                        c.from.0, c.from.1, c.to.0, c.to.1, c.from.0, c.from.1
                    )))
                }
                (Some((fs, _)), None) | (None, Some((fs, _))) => {
                    let (a, b) = if array(&c.from).is_some() { (&c.from, &c.to) } else { (&c.to, &c.from) };
                    return Err(c.origin.error(format!(
                        "`{}.{}` is an array of shape {fs:?} and `{}.{}` is not; connect one element (`{}.{}[1]`) or two arrays of the same shape",
                        a.0, a.1, b.0, b.1, a.0, a.1
                    )));
                }
            }
        }
        // Keyed by (unit, value reference, type): FMI 2.0 numbers each base
        // type on its own, so an Integer and a Real input may share a number.
        let mut fed: HashMap<(usize, u32, VarType), crate::scenario::Origin> = HashMap::new();
        for c in &connections {
            let here = &c.origin;
            let find = |(inst, var): &(String, String)| -> Result<(usize, crate::fmi::Variable), ScenarioError> {
                let &ui = index.get(inst.as_str()).ok_or_else(|| err(here, format!("connection names unit `{inst}`, which the scenario does not declare")))?;
                let v = units[ui]
                    .fmu
                    .md
                    .find(var)
                    .ok_or_else(|| err(here, format!("unit `{inst}` ({}) has no variable `{var}`{}", units[ui].fmu.label(), units[ui].fmu.md.why_missing(var))))?;
                Ok((ui, v.clone()))
            };
            let (fu, fv) = find(&c.from)?;
            let (tu, tv) = find(&c.to)?;
            let fname = format!("{}.{}", c.from.0, c.from.1);
            let tname = format!("{}.{}", c.to.0, c.to.1);
            if fv.causality != Causality::Output {
                return Err(err(
                    here,
                    format!(
                        "`{fname}` is {}, not an output; connections go from an output",
                        a_an(fv.causality)
                    ),
                ));
            }
            if tv.causality != Causality::Input {
                return Err(err(
                    here,
                    format!(
                        "`{tname}` is {}, not an input; connections go to an input",
                        a_an(tv.causality)
                    ),
                ));
            }
            connectable(&fv, &fname, &tv, &tname).map_err(|m| err(here, m))?;
            if let (Some(a), Some(b)) = (&fv.unit, &tv.unit) {
                if a != b {
                    return Err(err(
                        here,
                        format!("unit mismatch: `{fname}` is in {a} but `{tname}` is in {b}"),
                    ));
                }
            }
            if let Some(prev) = fed.insert((tu, tv.vr, tv.var_type), c.origin.clone()) {
                return Err(err(here, format!("input `{tname}` already has a source (connection at {}); an input takes one source", prev.line_text())));
            }
            let src_out = read_index(&mut units[fu], fv.vr, &c.from.1, fv.var_type);
            let interpolated = units[tu].model_exchange.is_some() || units[tu].fmu.interpolates_input(tv.vr);
            units[tu].inputs.push(InputPlan {
                vr: tv.vr,
                name: c.to.1.clone(),
                src_unit: fu,
                src_out,
                atol: 0.0,
                hold: false,
                var_type: tv.var_type,
                discrete: fv.is_discrete() || tv.is_discrete(),
                interpolated,
            });
        }
        // Unconnected inputs need a start value.
        for (ui, p) in units.iter().enumerate() {
            for v in p.fmu.md.variables.iter().filter(|v| v.causality == Causality::Input) {
                let connected = fed.contains_key(&(ui, v.vr, v.var_type));
                let set = p.settings.iter().any(|(_, name, _)| *name == v.name);
                if !connected && !set && v.start.is_none() {
                    return Err(err(
                        &scenario.units[ui].origin,
                        format!(
                            "input `{}.{}` ({}) is not connected and has no start value",
                            p.name,
                            v.name,
                            p.fmu.source.display()
                        ),
                    ));
                }
            }
        }
        // Recorded columns.
        let mut columns = Vec::new();
        let mut column_names = Vec::new();
        let out_line = scenario.section_origin("output");
        let mut column_types = Vec::new();
        let mut add_column = |units: &mut Vec<UnitPlan>, ui: usize, vr: u32, var: &str, ty: VarType| {
            let oi = read_index(&mut units[ui], vr, var, ty);
            // One column per name: an alias (FMI 3.0 `<Alias>`, or FMI 2.0
            // variables sharing a value reference) has its own column of the same values.
            let name = format!("{}.{}", units[ui].name, var);
            if !column_names.contains(&name) {
                columns.push((ui, oi));
                column_names.push(name);
                column_types.push(ty);
            }
        };
        match &scenario.record {
            None => {
                for ui in 0..units.len() {
                    let vars: Vec<(u32, String, VarType)> = units[ui]
                        .fmu
                        .md
                        .variables
                        .iter()
                        .filter(|v| v.causality == Causality::Output)
                        .map(|v| (v.vr, v.name.clone(), v.var_type))
                        .collect();
                    for (vr, name, ty) in vars {
                        add_column(&mut units, ui, vr, &name, ty);
                    }
                }
            }
            Some(patterns) => {
                for pat in patterns {
                    let mut hit = false;
                    for ui in 0..units.len() {
                        let vars: Vec<(u32, String, Causality, VarType)> = units[ui]
                            .fmu
                            .md
                            .variables
                            .iter()
                            .map(|v| (v.vr, v.name.clone(), v.causality, v.var_type))
                            .collect();
                        for (vr, name, causality, ty) in vars {
                            let full = format!("{}.{}", units[ui].name, name);
                            // Wildcards select outputs; an exact name may be any variable.
                            if (pat.contains('*') && causality == Causality::Output && glob(pat, &full))
                                || *pat == full
                            {
                                add_column(&mut units, ui, vr, &name, ty);
                                hit = true;
                            }
                        }
                    }
                    if !hit {
                        return Err(err(
                            &out_line,
                            format!("record pattern `{pat}` matches no Real variable, nor one of another type (wildcards match outputs, an exact `instance.variable` any variable)"),
                        ));
                    }
                }
            }
        }
        // `[engine] power_loss`: the friction power outputs (at most one a unit), read for their means.
        if let Some(engine) = &scenario.engine {
            let line = &engine.origin;
            for pat in &engine.power_loss {
                let mut hit = false;
                for p in units.iter_mut() {
                    let found: Vec<(u32, String)> = p
                        .fmu
                        .md
                        .variables
                        .iter()
                        .filter(|v| v.causality == Causality::Output && v.var_type == VarType::Real && glob(pat, &format!("{}.{}", p.name, v.name)))
                        .map(|v| (v.vr, v.name.clone()))
                        .collect();
                    for (vr, name) in found {
                        let i = read_index(p, vr, &name, VarType::Real);
                        if p.power_loss.is_some_and(|j| j != i) {
                            return Err(err(line, format!("[engine] power_loss: unit `{}` has two power-loss outputs, `{}` and `{name}` (one a unit: its mean is `instances.{}.power_loss`)", p.name, p.output_names[p.power_loss.unwrap_or(i)], p.name)));
                        }
                        p.power_loss = Some(i);
                        hit = true;
                    }
                }
                if !hit {
                    return Err(err(line, format!("[engine] power_loss: `{pat}` matches no Real output")));
                }
            }
        }
        // A Real variable `inst.var` named in `[simulation]`, read as an output:
        // (unit, output index), or the error `what: ...` for the scenario's line.
        let line = &scenario.section_origin("simulation");
        let sim_variable = |units: &mut Vec<UnitPlan>, what: &str, inst: &str, var: &str, hint: &str| {
            let &ui = index.get(inst).ok_or_else(|| err(line, format!("{what}: no unit `{inst}`{hint}")))?;
            let vr = units[ui]
                .fmu
                .md
                .find(var)
                .filter(|v| v.var_type == VarType::Real)
                .ok_or_else(|| err(line, format!("{what}: unit `{inst}` has no Real variable `{var}`")))?
                .vr;
            Ok::<_, ScenarioError>((ui, read_index(&mut units[ui], vr, var, VarType::Real)))
        };
        let cycle_variable = match &scenario.cycle {
            Some(c) => {
                let (inst, var) = &c.variable;
                let found = sim_variable(&mut units, "cycle_variable", inst, var, "")?;
                // A period written in pi is an angle: the variable must be one.
                let declared = units[found.0].fmu.md.find(var).and_then(|v| v.unit.clone());
                if let Some(u) = declared.filter(|u| c.angle && u != "rad") {
                    return Err(err(line, format!("cycle_variable `{inst}.{var}` has unit `{u}`, not an angle in `rad`: a cycle_period in pi counts an angle (give the period as a number in `{u}` otherwise)")));
                }
                Some(found)
            }
            None => None,
        };
        // Adaptive settling: the compared signals, as (unit, output index).
        let mut settle_signals = Vec::new();
        let mut settle_energy = None;
        if let Stop::Cycles { adaptive: Some(a), .. } = &scenario.stop {
            for (inst, var) in &a.signals {
                settle_signals.push(sim_variable(&mut units, "settle_signals", inst, var, "")?);
            }
            if let Some(e) = &a.energy {
                let ke = sim_variable(&mut units, "settle_energy", &e.kinetic.0, &e.kinetic.1, "")?;
                let w = sim_variable(&mut units, "settle_energy", &e.work.0, &e.work.1, "")?;
                settle_energy = Some([ke, w]);
            }
        }
        // `[engine] crank`: the crank train the engine report reads, with its angle recorded.
        if let Some(crank) = scenario.engine.as_ref().and_then(|e| e.crank.as_ref().map(|c| (c, &e.origin))) {
            let (name, line) = crank;
            let &ui = index.get(name.as_str()).ok_or_else(|| err(line, format!("[engine] crank: no unit `{name}`")))?;
            let theta = units[ui].fmu.md.find("theta").filter(|v| v.var_type == VarType::Real && v.causality == Causality::Output);
            if theta.is_none() {
                return Err(err(line, format!("[engine] crank: unit `{name}` has no Real output `theta` (the crank angle the engine report places every sample by)")));
            }
            if !column_names.iter().any(|c| *c == format!("{name}.theta")) {
                return Err(err(line, format!("[engine] crank: `{name}.theta` is not recorded, and the engine report needs it: add it to [output] record")));
            }
        }
        for p in units.iter_mut() {
            p.output_groups = ByType::new(p.outputs.iter().copied().zip(p.output_types.iter().copied()));
            p.input_groups = ByType::new(p.inputs.iter().map(|i| (i.vr, i.var_type)));
        }
        // Feedthrough of each read output from connected inputs.
        for p in units.iter_mut() {
            let md = &p.fmu.md;
            let inputs: Vec<usize> = p
                .inputs
                .iter()
                .filter_map(|i| md.variables.iter().position(|v| v.vr == i.vr && v.var_type == i.var_type))
                .collect();
            p.output_feedthrough = p
                .outputs
                .iter()
                .zip(&p.output_types)
                .map(|(&vr, &ty)| {
                    let Some(v) = md.variables.iter().find(|v| v.vr == vr && v.var_type == ty) else {
                        return false;
                    };
                    if v.causality != Causality::Output {
                        return false;
                    }
                    match &v.dependencies {
                        None => !inputs.is_empty(),
                        Some(deps) => deps.iter().any(|d| inputs.contains(d)),
                    }
                })
                .collect();
        }
        for p in units.iter_mut() {
            p.reads_connected_input = p
                .outputs
                .iter()
                .zip(&p.output_types)
                .any(|(vr, t)| p.inputs.iter().any(|i| i.vr == *vr && i.var_type == *t));
        }
        // Interface-Jacobian couplings.
        let mut couplings: Vec<CouplingPlan> = Vec::new();
        for c in &scenario.couplings {
            let plan = resolve_coupling(&c.force, &c.motion, c.origin.line.unwrap_or(0), &units, &index, &fed)
                .map_err(|m| c.origin.error(m))?;
            if let Some(prev) = couplings
                .iter()
                .find(|q| q.force_unit == plan.force_unit && q.motion_unit == plan.motion_unit)
            {
                return Err(c.origin.error(
                    format!(
                        "[[coupling]] force = \"{}\", motion = \"{}\" is declared twice (also at line {})",
                        c.force, c.motion, prev.line
                    ),
                ));
            }
            couplings.push(plan);
        }
        // The plan: per-connection tolerances, coupled forces, the unit order.
        let control = scenario.algorithm.control.as_ref();
        let atols: Vec<Vec<f64>> = units
            .iter()
            .map(|p| {
                p.inputs
                    .iter()
                    .map(|i| {
                        let src = &units[i.src_unit];
                        let name = format!("{}.{}", src.name, src.output_names[i.src_out]);
                        control
                            .map(|c| {
                                c.atol_for
                                    .iter()
                                    .find(|(pat, _)| glob(pat, &name))
                                    .map(|(_, a)| *a)
                                    .unwrap_or(c.atol)
                            })
                            .unwrap_or(0.0)
                    })
                    .collect()
            })
            .collect();
        for (p, a) in units.iter_mut().zip(atols) {
            for (i, a) in p.inputs.iter_mut().zip(a) {
                i.atol = a;
            }
        }
        for c in &couplings {
            for f in &c.forces {
                units[c.motion_unit].inputs[f.input].hold = true;
            }
        }
        let ordering = Ordering::plan(&units);
        if scenario.algorithm.control.is_some() {
            for p in &units {
                if !p.can_roll_back {
                    warnings.push(format!(
                        "unit `{}` cannot save and restore its state (canGetAndSetFMUstate=false): error control is off, fixed step {} s",
                        p.name, scenario.algorithm.step
                    ));
                }
            }
        }
        Ok(System {
            scenario,
            units,
            columns,
            column_names,
            column_types,
            cycle_variable,
            settle_signals,
            settle_energy,
            warnings,
            couplings,
            ordering,
        })
    }

    /// The value of a start attribute, for `inspect`.
    pub fn fmt_start(s: &Option<StartValue>) -> String {
        s.as_ref().map(|v| v.to_string()).unwrap_or_default()
    }
}

/// A setting of an FMI 3.0 `Int64`, `UInt32`, `UInt64` or `Binary` variable
/// `v`: an integer in the type's range, exactly (as a TOML integer, or as
/// decimal text: a `UInt64` above `i64::MAX` cannot be a TOML integer), or for
/// `Binary` the bytes as hex text (`"0a1b"`; `--set u.b=0a1b`). `Err`: why not.
fn wide_value(v: &crate::fmi::Variable, value: &toml::Value) -> Result<Value, String> {
    let (lo, hi) = v.ty().integer_range().unwrap_or((0, 0));
    let x: i128 = match (v.var_type, value) {
        (VarType::Binary, toml::Value::String(text)) => {
            return crate::fmi::md::unhex(text).map(Value::Binary).ok_or_else(|| "Binary values are hex text, two digits a byte (`\"0a1b\"`)".into())
        }
        (VarType::Binary, _) => return Err("Binary values are hex text in quotes, two digits a byte (`\"0a1b\"`)".into()),
        (_, toml::Value::Integer(x)) => i128::from(*x),
        // Decimal text: beyond i64, which TOML cannot write as an integer.
        (_, toml::Value::String(text)) if text.strip_prefix('-').unwrap_or(text).bytes().all(|c| c.is_ascii_digit()) && !text.trim_start_matches('-').is_empty() => {
            text.parse::<i128>().unwrap_or(i128::MAX)
        }
        _ => return Err(format!("{} values are integers", v.type_name())),
    };
    if x < lo || x > hi {
        return Err(format!("it is outside the range of {}, [{lo}, {hi}]", v.type_name()));
    }
    // In the type's range, so in its carrier's.
    Ok(match v.var_type {
        VarType::UInt64 => Value::UInt64(x as u64),
        _ => Value::Int64(x as i64),
    })
}

/// Whether a setting's `value` of variable `v` (of unit `unit`) is one the
/// model description admits: within the declared `min`/`max` (the variable's,
/// else its declared type's) and, for an Enumeration, one of its items.
fn admissible(unit: &str, v: &crate::fmi::Variable, value: &Value) -> Result<(), String> {
    let x = match value {
        Value::Real(x) => *x,
        Value::Integer(i) => f64::from(*i),
        // Declared bounds of 64-bit integers, compared as f64: exact below
        // 2^53, and within one unit in the last place of the bound beyond.
        Value::Int64(i) => *i as f64,
        Value::UInt64(i) => *i as f64,
        Value::Boolean(_) | Value::String(_) | Value::Binary(_) => return Ok(()),
    };
    if v.var_type == VarType::Enumeration && !v.items.is_empty() && v.item_name(x as i32).is_none() {
        return Err(enum_value_error(unit, v, &x.to_string()));
    }
    let below = v.min.is_some_and(|lo| x < lo);
    let above = v.max.is_some_and(|hi| x > hi);
    if below || above || x.is_nan() && (v.min.is_some() || v.max.is_some()) {
        let bound = |b: Option<f64>, inf: &str| b.map(|b| b.to_string()).unwrap_or_else(|| inf.to_string());
        return Err(format!(
            "`{unit}.{}` = {x} is outside its declared range [{}, {}] (min/max in the model description)",
            v.name,
            bound(v.min, "-inf"),
            bound(v.max, "inf")
        ));
    }
    Ok(())
}

/// `word` with its indefinite article: "a parameter", "an output", "an Integer".
fn a_an(word: impl std::fmt::Display) -> String {
    let w = word.to_string();
    let vowel = w.starts_with(|c: char| "aeiouAEIOU".contains(c));
    format!("{} {w}", if vowel { "an" } else { "a" })
}

/// "`unit.var` is an Enumeration of type `T`: VALUE is none of its items (a=1, b=2)".
fn enum_value_error(unit: &str, v: &crate::fmi::Variable, value: &str) -> String {
    let items: Vec<String> = v.items.iter().map(|(n, x)| format!("{n} = {x}")).collect();
    format!(
        "`{unit}.{}` is an Enumeration of type `{}`: {value} is none of its items ({}); give an item's name or value",
        v.name,
        v.declared_type.as_deref().unwrap_or("?"),
        items.join(", ")
    )
}

/// Whether output `from` (named `fname`) may feed input `to` (`tname`): the
/// same type, and for an Enumeration the same enumeration type (name and
/// items); or a widening that loses nothing: an integer into an integer type
/// holding its whole range (`Int8`..`Int32` -> `Int64`, `UInt8`..`UInt32` ->
/// `UInt64`, `UInt32` -> `Int64`, `Int8` -> `Int16`, ...), `Float32` ->
/// `Float64`, and an Enumeration into an integer type holding every item (in
/// FMI 2.0 an Enumeration output may feed an Integer input: both are
/// `fmi2Integer`), not the other way round (an integer may be no item of the
/// type). Integers never feed Reals (a user who wants a conversion says so in a
/// unit of its own). Reals must have equal declared units (checked by the
/// caller). Errors name both variables and their types.
fn connectable(from: &crate::fmi::Variable, fname: &str, to: &crate::fmi::Variable, tname: &str) -> Result<(), String> {
    use crate::fmi::md::Type;
    let enum_type = |v: &crate::fmi::Variable| {
        let items: Vec<String> = v.items.iter().map(|(n, x)| format!("{n}={x}")).collect();
        format!("Enumeration `{}` ({})", v.declared_type.as_deref().unwrap_or("?"), items.join(", "))
    };
    let (a, b) = (from.ty(), to.ty());
    // Integer types (not Enumerations) hold ranges; a widening holds the source's.
    let range = |t: Type| t.integer_range().filter(|_| t != Type::Enumeration);
    match (a, b) {
        (Type::Enumeration, Type::Enumeration) => {
            if from.declared_type == to.declared_type && from.items == to.items {
                Ok(())
            } else {
                Err(format!(
                    "enumeration type mismatch: `{fname}` is {} but `{tname}` is {}; an Enumeration connects to an Enumeration of the same type",
                    enum_type(from),
                    enum_type(to)
                ))
            }
        }
        (Type::Enumeration, t) if range(t).is_some_and(|(lo, hi)| from.items.iter().all(|&(_, x)| (lo..=hi).contains(&i128::from(x)))) => Ok(()),
        (t, Type::Enumeration) if range(t).is_some() => Err(format!(
            "type mismatch: `{fname}` is {} but `{tname}` is {}: an integer may take values that are no item; connect an Enumeration of that type (an Enumeration output may feed an integer input, not the reverse)",
            from.type_name(),
            enum_type(to)
        )),
        (a, b) if a == b => Ok(()),
        (Type::Float32, Type::Float64) => Ok(()),
        (a, b) if range(a).zip(range(b)).is_some_and(|((lo, hi), (tlo, thi))| tlo <= lo && hi <= thi) => Ok(()),
        _ => Err(format!(
            "type mismatch: `{fname}` is {} but `{tname}` is {}; a connection joins two variables of the same type, or widens one without loss (an integer into an integer type holding its range, e.g. Int32 -> Int64 or UInt32 -> UInt64; Float32 -> Float64; Enumeration -> Integer)",
            from.type_name(),
            to.type_name()
        )),
    }
}

/// Check one `[[coupling]]` against the resolved units and connections and plan it.
/// `fed` maps (unit, input vr, type) to where the connection feeding it is. Errors are
/// messages for the coupling's line.
fn resolve_coupling(
    force: &str,
    motion: &str,
    line: usize,
    units: &[UnitPlan],
    index: &HashMap<&str, usize>,
    fed: &HashMap<(usize, u32, VarType), crate::scenario::Origin>,
) -> Result<CouplingPlan, String> {
    let find = |role: &str, name: &str| {
        index.get(name).copied().ok_or_else(|| {
            format!("[[coupling]] {role} = \"{name}\": the scenario declares no unit `{name}`")
        })
    };
    let fu = find("force", force)?;
    let mu = find("motion", motion)?;
    if fu == mu {
        return Err(format!(
            "[[coupling]] force and motion are the same unit `{force}`"
        ));
    }
    let (fp, mp) = (&units[fu], &units[mu]);
    // A model-exchange force unit's interface Jacobian is the FMU's own
    // fmi2GetDirectionalDerivative at the communication point (its outputs are
    // functions of its states and inputs there); a model-exchange motion unit
    // takes the Jacobian inputs as any other inputs.
    let provides = if fp.model_exchange.is_some() {
        fp.fmu.me_provides_directional_derivative()
    } else {
        fp.fmu.provides_directional_derivative()
    };
    if !provides {
        return Err(format!(
            "[[coupling]] force unit `{force}` ({}) does not provide directional derivatives (providesDirectionalDerivative)",
            fp.fmu.label()
        ));
    }
    // Force connections: force unit output -> motion unit input.
    let force_conns: Vec<usize> = (0..mp.inputs.len())
        .filter(|&j| mp.inputs[j].src_unit == fu)
        .collect();
    // Kinematic connections: motion unit output -> force unit input.
    let kin_conns: Vec<usize> = (0..fp.inputs.len())
        .filter(|&j| fp.inputs[j].src_unit == mu)
        .collect();
    if force_conns.is_empty() || kin_conns.is_empty() {
        return Err(format!(
            "[[coupling]] `{force}` and `{motion}` must be connected both ways (outputs of `{force}` to inputs of `{motion}` and back); found {} connection(s) `{force}` -> `{motion}` and {} `{motion}` -> `{force}`",
            force_conns.len(),
            kin_conns.len()
        ));
    }
    let mut plan = CouplingPlan {
        force_unit: fu,
        motion_unit: mu,
        unknowns: Vec::new(),
        knowns: Vec::new(),
        known_src: Vec::new(),
        forces: Vec::new(),
        partials: Vec::new(),
        line,
    };
    let mut tried = Vec::new();
    for &j in &force_conns {
        let fin = &mp.inputs[j];
        for &kj in &kin_conns {
            let kin = &fp.inputs[kj];
            let k_name = &mp.output_names[kin.src_out];
            let name = partial_name(&fin.name, k_name);
            let Some(v) = mp.fmu.md.find(&name) else {
                tried.push(name);
                continue;
            };
            if v.causality != Causality::Input || v.var_type != VarType::Real {
                return Err(format!(
                    "[[coupling]] `{motion}.{name}` must be a Real input (dF/dk of `{motion}.{}` with respect to `{motion}.{k_name}`), but it is {} {}",
                    fin.name, a_an(v.var_type), v.causality
                ));
            }
            if let Some(l) = fed.get(&(mu, v.vr, v.var_type)) {
                return Err(format!(
                    "[[coupling]] `{motion}.{name}` is set by the coupling and must not be connected (connection at {})",
                    l.line_text()
                ));
            }
            if mp.settings.iter().any(|(_, set, _)| *set == v.name) {
                return Err(format!(
                    "[[coupling]] `{motion}.{name}` is set by the coupling at every step; remove it from [unit.parameters]"
                ));
            }
            let src_vr = fp.outputs[fin.src_out];
            let unknown = match plan.unknowns.iter().position(|&u| u == src_vr) {
                Some(i) => i,
                None => {
                    plan.unknowns.push(src_vr);
                    plan.unknowns.len() - 1
                }
            };
            let force_i = match plan.forces.iter().position(|f| f.input == j) {
                Some(i) => i,
                None => {
                    plan.forces.push(CoupledForce { input: j, unknown });
                    plan.forces.len() - 1
                }
            };
            let known = match plan.knowns.iter().position(|&k| k == kin.vr) {
                Some(i) => i,
                None => {
                    plan.knowns.push(kin.vr);
                    plan.known_src.push(kin.src_out);
                    plan.knowns.len() - 1
                }
            };
            plan.partials.push(Partial {
                vr: v.vr,
                name,
                force: force_i,
                known,
            });
        }
    }
    if plan.partials.is_empty() {
        let shown: Vec<&str> = tried.iter().take(4).map(|s| s.as_str()).collect();
        return Err(format!(
            "[[coupling]] force = \"{force}\", motion = \"{motion}\": `{motion}` ({}) has none of the linearisation inputs <F_in>__d_<k> for these connections (looked for e.g. {})",
            mp.fmu.label(),
            shown.join(", ")
        ));
    }
    Ok(plan)
}


impl Ordering {
    /// The unit order for `units` (connections and feedthrough resolved).
    fn plan(units: &[UnitPlan]) -> Ordering {
        let n = units.len();
        // Feedthrough edges: src -> dst when the source output feeds through from the source's inputs.
        let mut ft_edges = Vec::new();
        let mut all_edges = Vec::new();
        for (d, p) in units.iter().enumerate() {
            for i in &p.inputs {
                all_edges.push((i.src_unit, d));
                if units[i.src_unit].output_feedthrough[i.src_out] {
                    ft_edges.push((i.src_unit, d));
                }
            }
        }
        let (order_ft, has_loops) = order(n, &ft_edges, |_| false);
        // Without algebraic loops, a unit with inputs and feedthrough whose every
        // connected output feeds through is read after its inputs are set, before
        // any unit that uses those outputs (the order follows the feedthrough
        // edges): reading it before as well would cost a film unit a second
        // evaluation per step, with the old inputs. A unit with a connected state
        // output (the crank train's kinematics) must be read first.
        let read_after_inputs: Vec<bool> = (0..n)
            .map(|u| {
                let p = &units[u];
                !has_loops
                    && p.has_feedthrough()
                    && !p.inputs.is_empty()
                    && units.iter().all(|d| {
                        d.inputs
                            .iter()
                            .all(|i| i.src_unit != u || p.output_feedthrough[i.src_out])
                    })
            })
            .collect();
        let propagation = order_ft
            .into_iter()
            .filter(|&u| !units[u].inputs.is_empty())
            .collect();
        let (gauss_seidel, _) = order(n, &all_edges, |u| !units[u].has_feedthrough());
        Ordering {
            propagation,
            has_loops,
            loops: cycles(n, &ft_edges),
            read_after_inputs,
            gauss_seidel,
        }
    }
}

/// Topological order of `n` nodes over `edges` (a -> b); when a cycle blocks,
/// take the remaining node preferred by `prefer` (then the lowest index).
/// Returns the order and whether a cycle was broken.
fn order(n: usize, edges: &[(usize, usize)], prefer: impl Fn(usize) -> bool) -> (Vec<usize>, bool) {
    let mut indeg = vec![0usize; n];
    for &(_, b) in edges {
        indeg[b] += 1;
    }
    let mut done = vec![false; n];
    let mut out = Vec::with_capacity(n);
    let mut cyclic = false;
    while out.len() < n {
        let next = (0..n)
            .find(|&i| !done[i] && indeg[i] == 0)
            .unwrap_or_else(|| {
                cyclic = true;
                (0..n)
                    .find(|&i| !done[i] && prefer(i))
                    .or_else(|| (0..n).find(|&i| !done[i]))
                    .unwrap_or(0)
            });
        done[next] = true;
        out.push(next);
        for &(a, b) in edges {
            if a == next && !done[b] {
                indeg[b] = indeg[b].saturating_sub(1);
            }
        }
    }
    (out, cyclic)
}

/// The cycles of the graph of `n` nodes over `edges`: its strongly connected
/// components that contain a cycle (two or more nodes, or one with an edge to
/// itself), each in ascending node order, ordered by their first node.
fn cycles(n: usize, edges: &[(usize, usize)]) -> Vec<Vec<usize>> {
    // reach[a][b]: a path of one or more edges from a to b (transitive closure).
    let mut reach = vec![vec![false; n]; n];
    for &(a, b) in edges {
        reach[a][b] = true;
    }
    for k in 0..n {
        for a in 0..n {
            if reach[a][k] {
                for b in 0..n {
                    reach[a][b] |= reach[k][b];
                }
            }
        }
    }
    let mut seen = vec![false; n];
    let mut out = Vec::new();
    for a in 0..n {
        if seen[a] || !reach[a][a] {
            continue;
        }
        let c: Vec<usize> = (0..n).filter(|&b| b == a || (reach[a][b] && reach[b][a])).collect();
        for &b in &c {
            seen[b] = true;
        }
        out.push(c);
    }
    out
}

impl System {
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
    fn glob_matches_stars() {
        assert!(super::glob("crank.*", "crank.theta"));
        assert!(!super::glob("crank.*", "cranks.theta"));
        assert!(super::glob("*.fx", "bearing_rear.fx"));
        assert!(super::glob("b*_rear.f*", "bearing_rear.fx"));
        assert!(!super::glob("*.fx", "bearing_rear.fy"));
    }

    #[test]
    fn order_breaks_cycles_deterministically() {
        // 0 -> 1 -> 2 -> 0 (a cycle) and 3 independent: the first free node is 3;
        // then the cycle is broken at the preferred node 1.
        let (o, cyclic) = super::order(4, &[(0, 1), (1, 2), (2, 0)], |u| u == 1);
        assert!(cyclic);
        assert_eq!(o, vec![3, 1, 2, 0]);
        let (o, cyclic) = super::order(3, &[(2, 1), (1, 0)], |_| false);
        assert!(!cyclic);
        assert_eq!(o, vec![2, 1, 0]);
    }

    #[test]
    fn cycles_are_the_strongly_connected_parts_with_a_loop() {
        // 0 <-> 1, 1 -> 2 (not in a loop), 3 -> 3 (a unit feeding itself), 4 -> 5 -> 6 -> 4.
        let edges = [(0, 1), (1, 0), (1, 2), (3, 3), (4, 5), (5, 6), (6, 4)];
        assert_eq!(super::cycles(7, &edges), vec![vec![0, 1], vec![3], vec![4, 5, 6]]);
        assert!(super::cycles(3, &[(0, 1), (1, 2)]).is_empty());
    }
}
