//! [`System::build`]: the scenario resolved against its FMUs in small passes,
//! one function each, called by `build` in a fixed order. That order is the
//! order errors are found in: a scenario with two errors reports the one of
//! the earlier pass (and within a pass, of the earlier unit, connection or
//! pattern) first.
//!
//! The checks that need only the scenario and the descriptions take the units
//! by shared reference and return what they resolved (here
//! [`recorded_variables`] and [`check_engine_crank`]; the settings, connection
//! and coupling checks in their own modules). The passes that add to the
//! units' plans take them by `&mut`: those that can fail (`read_*`, adding the
//! outputs a scenario key names) fail on the key they read, the others
//! (`add_*`, `plan_*`, `mark_*`) never fail.
//!
//! Must never: instantiate a unit (FMUs are opened or loaded only), or change
//! the scenario.

use super::connections::{self, ResolvedConnection};
use super::couplings::resolve_couplings;
use super::settings::{model_exchange_settings, resolve_settings};
use super::{glob, ByType, InputPlan, Ordering, System, UnitIndex, UnitPlan, Value};
use crate::coupling::CouplingPlan;
use crate::fmi::md::{Causality, VarRef, VarType};
use crate::fmi::Fmu;
use crate::scenario::{Scenario, ScenarioError, Stop, UnitDecl};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

impl System {
    /// Open the FMUs and check the scenario against them: the passes of this
    /// module, in the order errors are found in.
    pub fn build(scenario: Scenario) -> Result<System, ScenarioError> {
        scenario.check_bounds()?;
        let mut warnings = Vec::new();
        let mut units = load_units(&scenario, &mut warnings)?;
        let index = unit_index(&scenario);
        let connections = connections::expand_arrays(&scenario.connections, &units, &index)?;
        let (resolved, fed) = connections::resolve_connections(&connections, &units, &index)?;
        add_inputs(&mut units, &resolved);
        connections::check_unconnected_inputs(&scenario, &units, &fed)?;
        let recorded = recorded_variables(&scenario, &units)?;
        let columns = add_columns(&mut units, &recorded);
        read_power_loss(&scenario, &mut units)?;
        let cycle_variable = read_cycle_variable(&scenario, &mut units, &index)?;
        let (settle_signals, settle_energy) = read_settling(&scenario, &mut units, &index)?;
        check_engine_crank(&scenario, &units, &index, &columns.names)?;
        plan_groups_by_type(&mut units);
        plan_feedthrough(&mut units);
        mark_reads_connected_input(&mut units);
        let couplings = resolve_couplings(&scenario, &units, &index, &fed)?;
        plan_tolerances(&scenario, &mut units);
        mark_coupled_forces(&mut units, &couplings);
        let ordering = Ordering::plan(&units);
        warnings.extend(roll_back_warnings(&scenario, &units));
        Ok(System {
            scenario,
            units,
            columns: columns.columns,
            column_names: columns.names,
            column_types: columns.types,
            cycle_variable,
            settle_signals,
            settle_energy,
            warnings,
            couplings,
            ordering,
        })
    }
}

impl UnitPlan {
    /// The index into `outputs` of variable `vr` of type `ty` (named `name`),
    /// added to the values read at each communication point when it is not read
    /// yet. A value reference may alias variables of different types (FMI 2.0.4
    /// section 2.2.7): the type is part of the key.
    fn read_output(&mut self, vr: VarRef, name: &str, ty: VarType) -> usize {
        if let Some(i) = (0..self.outputs.len()).find(|&i| self.outputs[i] == vr && self.output_types[i] == ty) {
            return i;
        }
        self.outputs.push(vr);
        self.output_names.push(name.to_string());
        self.output_types.push(ty);
        self.outputs.len() - 1
    }
}

/// A value read at each communication point: (unit, index into its outputs).
type OutputRef = (usize, usize);

/// The FMUs opened so far, by canonical path and hosting: the units of one FMU
/// (hosted alike) share it.
type OpenedFmus = HashMap<(PathBuf, bool), Arc<Fmu>>;

/// Load the units' descriptions and resolve each unit's settings and
/// interface, unit by unit in scenario order (so a bad setting of one unit is
/// found before a later unit's FMU fails to load): one plan per unit, without
/// inputs or outputs yet. The descriptions' warnings go to `warnings`.
fn load_units(scenario: &Scenario, warnings: &mut Vec<String>) -> Result<Vec<UnitPlan>, ScenarioError> {
    let mut opened = OpenedFmus::new();
    scenario
        .units
        .iter()
        .map(|u| {
            let fmu = open_fmu(&mut opened, u, warnings)?;
            let settings = resolve_settings(u, &fmu, &scenario.dir)?;
            let model_exchange = model_exchange_settings(u, &fmu).map_err(|m| u.origin.error(m))?;
            Ok(unit_plan(u, fmu, settings, model_exchange))
        })
        .collect()
}

/// Unit `u`'s FMU: the one opened for an earlier unit of the same file and
/// hosting, else opened now. An isolated unit's FMU is only opened (its
/// description read): its library is loaded in the unit's host process, never
/// in this one. A description's warnings are added once per file. The error
/// (the FMU does not open or load) is at the unit's line.
fn open_fmu(opened: &mut OpenedFmus, u: &UnitDecl, warnings: &mut Vec<String>) -> Result<Arc<Fmu>, ScenarioError> {
    let key = (u.fmu.canonicalize().unwrap_or(u.fmu.clone()), u.hosting.isolated());
    if let Some(f) = opened.get(&key) {
        return Ok(f.clone());
    }
    let f = if u.hosting.isolated() { Fmu::open(&u.fmu) } else { Fmu::load(&u.fmu) }
        .map_err(|e| u.origin.error(format!("unit `{}`: {e}", u.name)))?;
    if !opened.keys().any(|(p, _)| *p == key.0) {
        for w in &f.md.warnings {
            warnings.push(format!("{}: {w}", u.fmu.display()));
        }
    }
    opened.insert(key, f.clone());
    Ok(f)
}

/// The plan of unit `u` as loaded: its FMU, settings, interface, hosting and
/// capabilities; no inputs or outputs yet (the later passes add them).
fn unit_plan(
    u: &UnitDecl,
    fmu: Arc<Fmu>,
    settings: Vec<(VarRef, String, Value)>,
    model_exchange: Option<crate::fmi::me::MeSettings>,
) -> UnitPlan {
    UnitPlan {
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
    }
}

/// Each unit's index by its name (names are unique: the scenario's rules).
fn unit_index(scenario: &Scenario) -> UnitIndex<'_> {
    scenario.units.iter().enumerate().map(|(i, u)| (u.name.as_str(), i)).collect()
}

/// Add the resolved connections to the plans, in order: each source output
/// read, each receiving unit's input (tolerance and coupled-force hold are
/// planned later).
fn add_inputs(units: &mut [UnitPlan], resolved: &[ResolvedConnection]) {
    for c in resolved {
        let src_out = units[c.from_unit].read_output(c.from.var_ref(), &c.decl.from.1, c.from.var_type);
        let to = &mut units[c.to_unit];
        let interpolated = to.model_exchange.is_some() || to.fmu.interpolates_input(c.to.var_ref());
        to.inputs.push(InputPlan {
            vr: c.to.var_ref(),
            name: c.decl.to.1.clone(),
            src_unit: c.from_unit,
            src_out,
            atol: 0.0,
            hold: false,
            var_type: c.to.var_type,
            discrete: c.from.is_discrete() || c.to.is_discrete(),
            interpolated,
        });
    }
}

/// The record-pattern check: the variables `[output] record` selects, as
/// (unit, index into its description's variables), in the order their columns
/// are made. Without `record`, every output of every unit; else pattern by
/// pattern, unit by unit, in description order: a wildcard pattern selects
/// outputs, an exact `instance.variable` any variable. A pattern that selects
/// nothing is the error, at `[output]`.
fn recorded_variables(scenario: &Scenario, units: &[UnitPlan]) -> Result<Vec<(usize, usize)>, ScenarioError> {
    let variables = units
        .iter()
        .enumerate()
        .flat_map(|(ui, p)| p.fmu.md.variables.iter().enumerate().map(move |(vi, v)| (ui, vi, &p.name, v)));
    let Some(patterns) = &scenario.record else {
        return Ok(variables.filter(|(_, _, _, v)| v.causality == Causality::Output).map(|(ui, vi, _, _)| (ui, vi)).collect());
    };
    let mut selected = Vec::new();
    for pat in patterns {
        let before = selected.len();
        for (ui, vi, unit, v) in variables.clone() {
            let full = format!("{unit}.{}", v.name);
            // Wildcards select outputs; an exact name may be any variable.
            if (pat.contains('*') && v.causality == Causality::Output && glob(pat, &full)) || *pat == full {
                selected.push((ui, vi));
            }
        }
        if selected.len() == before {
            return Err(scenario.section_origin("output").error(format!(
                "record pattern `{pat}` matches no Real variable, nor one of another type (wildcards match outputs, an exact `instance.variable` any variable)"
            )));
        }
    }
    Ok(selected)
}

/// The recorded columns: (unit, index into its outputs), `instance.variable`
/// names and types.
#[derive(Default)]
struct Columns {
    columns: Vec<OutputRef>,
    names: Vec<String>,
    types: Vec<VarType>,
}

/// Read the `recorded` variables ([`recorded_variables`]) and make their
/// columns, one per name: an alias (FMI 3.0 `<Alias>`, or FMI 2.0 variables
/// sharing a value reference) has its own column of the same values.
fn add_columns(units: &mut [UnitPlan], recorded: &[(usize, usize)]) -> Columns {
    let mut c = Columns::default();
    for &(ui, vi) in recorded {
        let fmu = units[ui].fmu.clone();
        let v = &fmu.md.variables[vi];
        let oi = units[ui].read_output(v.var_ref(), &v.name, v.var_type);
        let name = format!("{}.{}", units[ui].name, v.name);
        if !c.names.contains(&name) {
            c.columns.push((ui, oi));
            c.names.push(name);
            c.types.push(v.var_type);
        }
    }
    c
}

/// `[engine] power_loss`: read the friction power outputs its patterns match
/// (Real outputs, at most one a unit, whose means the summary reports). The
/// error, at `[engine]`: a pattern matching nothing, or two outputs of a unit.
fn read_power_loss(scenario: &Scenario, units: &mut [UnitPlan]) -> Result<(), ScenarioError> {
    let Some(engine) = &scenario.engine else {
        return Ok(());
    };
    let line = &engine.origin;
    for pat in &engine.power_loss {
        let mut hit = false;
        for p in units.iter_mut() {
            let found: Vec<(VarRef, String)> = p
                .fmu
                .md
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Output && v.var_type == VarType::Real && glob(pat, &format!("{}.{}", p.name, v.name)))
                .map(|v| (v.var_ref(), v.name.clone()))
                .collect();
            for (vr, name) in found {
                let i = p.read_output(vr, &name, VarType::Real);
                if p.power_loss.is_some_and(|j| j != i) {
                    return Err(line.error(format!("[engine] power_loss: unit `{}` has two power-loss outputs, `{}` and `{name}` (one a unit: its mean is `instances.{}.power_loss`)", p.name, p.output_names[p.power_loss.unwrap_or(i)], p.name)));
                }
                p.power_loss = Some(i);
                hit = true;
            }
        }
        if !hit {
            return Err(line.error(format!("[engine] power_loss: `{pat}` matches no Real output")));
        }
    }
    Ok(())
}

/// Read the Real variable `inst.var` that a `[simulation]` key (`what`) names:
/// (unit, index into its outputs), or the error `what: ...` at `[simulation]`.
fn read_simulation_variable(scenario: &Scenario, units: &mut [UnitPlan], index: &UnitIndex, what: &str, inst: &str, var: &str) -> Result<OutputRef, ScenarioError> {
    let line = scenario.section_origin("simulation");
    let &ui = index.get(inst).ok_or_else(|| line.error(format!("{what}: no unit `{inst}`")))?;
    let vr = units[ui]
        .fmu
        .md
        .find(var)
        .filter(|v| v.var_type == VarType::Real)
        .ok_or_else(|| line.error(format!("{what}: unit `{inst}` has no Real variable `{var}`")))?
        .var_ref();
    Ok((ui, units[ui].read_output(vr, var, VarType::Real)))
}

/// `cycle_variable`: read it, and check that a `cycle_period` written in pi
/// counts an angle (the variable's declared unit, when it has one, is `rad`).
fn read_cycle_variable(scenario: &Scenario, units: &mut [UnitPlan], index: &UnitIndex) -> Result<Option<OutputRef>, ScenarioError> {
    let Some(c) = &scenario.cycle else {
        return Ok(None);
    };
    let (inst, var) = &c.variable;
    let found = read_simulation_variable(scenario, units, index, "cycle_variable", inst, var)?;
    // A period written in pi is an angle: the variable must be one.
    let declared = units[found.0].fmu.md.find(var).and_then(|v| v.unit.clone());
    if let Some(u) = declared.filter(|u| c.angle && u != "rad") {
        return Err(scenario.section_origin("simulation").error(format!("cycle_variable `{inst}.{var}` has unit `{u}`, not an angle in `rad`: a cycle_period in pi counts an angle (give the period as a number in `{u}` otherwise)")));
    }
    Ok(Some(found))
}

/// Adaptive settling: read the compared signals (`settle_signals`) and the
/// energy criterion's kinetic energy and work (`settle_energy`), each as
/// (unit, index into its outputs).
fn read_settling(scenario: &Scenario, units: &mut [UnitPlan], index: &UnitIndex) -> Result<(Vec<OutputRef>, Option<[OutputRef; 2]>), ScenarioError> {
    let mut settle_signals = Vec::new();
    let mut settle_energy = None;
    if let Stop::Cycles { adaptive: Some(a), .. } = &scenario.stop {
        for (inst, var) in &a.signals {
            settle_signals.push(read_simulation_variable(scenario, units, index, "settle_signals", inst, var)?);
        }
        if let Some(e) = &a.energy {
            let ke = read_simulation_variable(scenario, units, index, "settle_energy", &e.kinetic.0, &e.kinetic.1)?;
            let w = read_simulation_variable(scenario, units, index, "settle_energy", &e.work.0, &e.work.1)?;
            settle_energy = Some([ke, w]);
        }
    }
    Ok((settle_signals, settle_energy))
}

/// `[engine] crank`: the crank train the engine report reads is a declared
/// unit with a Real output `theta`, and `theta` is recorded (`column_names`).
/// The error is at `[engine]`.
fn check_engine_crank(scenario: &Scenario, units: &[UnitPlan], index: &UnitIndex, column_names: &[String]) -> Result<(), ScenarioError> {
    let Some(engine) = &scenario.engine else {
        return Ok(());
    };
    let Some(name) = &engine.crank else {
        return Ok(());
    };
    let line = &engine.origin;
    let &ui = index.get(name.as_str()).ok_or_else(|| line.error(format!("[engine] crank: no unit `{name}`")))?;
    let theta = units[ui].fmu.md.find("theta").filter(|v| v.var_type == VarType::Real && v.causality == Causality::Output);
    if theta.is_none() {
        return Err(line.error(format!("[engine] crank: unit `{name}` has no Real output `theta` (the crank angle the engine report places every sample by)")));
    }
    if !column_names.iter().any(|c| *c == format!("{name}.theta")) {
        return Err(line.error(format!("[engine] crank: `{name}.theta` is not recorded, and the engine report needs it: add it to [output] record")));
    }
    Ok(())
}

/// Each unit's outputs and inputs grouped by the `Get`/`Set` function that
/// reads or sets them ([`ByType`]), once every output is read.
fn plan_groups_by_type(units: &mut [UnitPlan]) {
    for p in units.iter_mut() {
        p.output_groups = ByType::new(p.outputs.iter().copied().zip(p.output_types.iter().copied()));
        p.input_groups = ByType::new(p.inputs.iter().map(|i| (i.vr, i.var_type)));
    }
}

/// Feedthrough of each read output from the unit's connected inputs: its
/// declared dependencies (`<ModelStructure>`), or, without a declaration, any
/// connected input. A read variable that is not an output does not feed through.
fn plan_feedthrough(units: &mut [UnitPlan]) {
    for p in units.iter_mut() {
        let md = &p.fmu.md;
        let inputs: Vec<usize> = p
            .inputs
            .iter()
            .filter_map(|i| md.variables.iter().position(|v| v.var_ref() == i.vr && v.var_type == i.var_type))
            .collect();
        p.output_feedthrough = p
            .outputs
            .iter()
            .zip(&p.output_types)
            .map(|(&vr, &ty)| {
                let Some(v) = md.variables.iter().find(|v| v.var_ref() == vr && v.var_type == ty) else {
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
}

/// Mark the units that read (record) one of their own connected inputs: they
/// are read again after their inputs are set ([`UnitPlan::reads_connected_input`]).
fn mark_reads_connected_input(units: &mut [UnitPlan]) {
    for p in units.iter_mut() {
        p.reads_connected_input = p
            .outputs
            .iter()
            .zip(&p.output_types)
            .any(|(vr, t)| p.inputs.iter().any(|i| i.vr == *vr && i.var_type == *t));
    }
}

/// Each connection's absolute tolerance: that of the most specific
/// `[algorithm.atol_for]` pattern matching the source output (the scenario
/// keeps them most specific first), else `atol`; 0 without error control.
fn plan_tolerances(scenario: &Scenario, units: &mut [UnitPlan]) {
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
}

/// Mark the motion units' inputs that are coupled forces of a `[[coupling]]`
/// ([`InputPlan::hold`]).
fn mark_coupled_forces(units: &mut [UnitPlan], couplings: &[CouplingPlan]) {
    for c in couplings {
        for f in &c.forces {
            units[c.motion_unit].inputs[f.input].hold = true;
        }
    }
}

/// With error control, a warning for each unit that cannot save and restore
/// its state (then the run keeps the fixed step).
fn roll_back_warnings(scenario: &Scenario, units: &[UnitPlan]) -> Vec<String> {
    if scenario.algorithm.control.is_none() {
        return Vec::new();
    }
    units
        .iter()
        .filter(|p| !p.can_roll_back)
        .map(|p| {
            format!(
                "unit `{}` cannot save and restore its state (canGetAndSetFMUstate=false): error control is off, fixed step {} s",
                p.name, scenario.algorithm.step
            )
        })
        .collect()
}


#[cfg(test)]
mod tests {
    use crate::scenario::Scenario;
    use crate::system::System;
    use std::path::Path;

    /// An FMI 2.0 co-simulation FMU as a folder: a parameter `k`, an input `u`
    /// without a start value, an output `y`. Its library is an empty file: the
    /// units are isolated, so `build` only reads the description (`Fmu::open`).
    const DESCRIPTION: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="mini" guid="{mini}" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="mini"/>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="3"/></Outputs></ModelStructure>
</fmiModelDescription>
"#;

    /// The FMU folder `dir/mini` with the model description `description`
    /// and an empty library (never loaded: the units are isolated).
    fn mini(dir: &Path, description: &str) {
        let fmu = dir.join("mini");
        std::fs::create_dir_all(fmu.join("binaries/linux64")).unwrap();
        std::fs::write(fmu.join("binaries/linux64/mini.so"), "").unwrap();
        std::fs::write(fmu.join("modelDescription.xml"), description).unwrap();
    }

    /// The first error `System::build` finds in the scenario `sections` (after
    /// `[simulation]` and `[algorithm]`), with units of the FMU above in `dir`.
    fn first_error(dir: &Path, sections: &str) -> String {
        mini(dir, DESCRIPTION);
        let file = dir.join("s.toml");
        std::fs::write(&file, format!("[simulation]\nstop_time = 1\n[algorithm]\nstep = 0.1\n{sections}")).unwrap();
        let scenario = Scenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
        match System::build(scenario) {
            Ok(_) => panic!("the scenario has errors:\n{sections}"),
            Err(e) => e.to_string(),
        }
    }

    /// `System::build` of the scenario `sections` with units of the FMU above
    /// given a Real output `theta` too (vr 3), in `dir`: its warnings, or the error.
    fn build_with_theta(dir: &Path, algorithm: &str, sections: &str) -> Result<Vec<String>, String> {
        let theta = r#"    <ScalarVariable name="theta" valueReference="3" causality="output" variability="continuous"><Real/></ScalarVariable>
  </ModelVariables>"#;
        let description = DESCRIPTION.replacen("  </ModelVariables>", theta, 1).replace(r#"<Unknown index="3"/>"#, r#"<Unknown index="3"/><Unknown index="4"/>"#);
        mini(dir, &description);
        let file = dir.join("s.toml");
        std::fs::write(&file, format!("[simulation]\nstop_time = 1\n[algorithm]\nstep = 0.1\n{algorithm}{sections}")).unwrap();
        let scenario = Scenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
        System::build(scenario).map(|s| s.warnings).map_err(|e| e.to_string())
    }

    #[test]
    fn engine_crank_needs_the_cranks_theta_recorded() {
        let d = tempfile::tempdir().unwrap();
        let unit = "[[unit]]\nname = \"a\"\nfmu = \"mini\"\nisolate = true\n[unit.parameters]\nu = 0.0\n";
        let recorded = |what: &str| format!("[output]\nrecord = [{what}]\n[engine]\ncrank = \"a\"\n{unit}");
        assert!(build_with_theta(d.path(), "", &recorded("\"a.theta\", \"a.y\"")).is_ok());
        let e = build_with_theta(d.path(), "", &recorded("\"a.y\"")).unwrap_err();
        assert!(e.contains("[engine] crank: `a.theta` is not recorded"), "{e}");
        let e = build_with_theta(d.path(), "", &recorded("\"a.theta\"").replace("crank = \"a\"", "crank = \"b\"")).unwrap_err();
        assert!(e.contains("[engine] crank: no unit `b`"), "{e}");
    }

    #[test]
    fn error_control_with_a_unit_that_cannot_roll_back_is_warned_of_by_name() {
        // `mini` declares no canGetAndSetFMUstate: it cannot save its state
        let d = tempfile::tempdir().unwrap();
        let unit = "[[unit]]\nname = \"a\"\nfmu = \"mini\"\nisolate = true\n[unit.parameters]\nu = 0.0\n";
        let controlled = build_with_theta(d.path(), "rtol = 1e-4\n", unit).unwrap();
        let expected = "unit `a` cannot save and restore its state (canGetAndSetFMUstate=false): error control is off, fixed step 0.1 s";
        assert!(controlled.iter().any(|w| w == expected), "{controlled:?}");
        let fixed = build_with_theta(d.path(), "", unit).unwrap();
        assert!(!fixed.iter().any(|w| w.contains("cannot save and restore")), "{fixed:?}");
    }

    #[test]
    fn an_output_without_declared_dependencies_feeds_through_from_any_connected_input() {
        // `mini`'s y is an <Unknown> without `dependencies`: FMI 2.0.4 section
        // 2.2.8 reads that as depending on every input. b's input u is
        // connected (from a.y), so b.y feeds through; a's u is set, not
        // connected, so a.y does not.
        let d = tempfile::tempdir().unwrap();
        mini(d.path(), DESCRIPTION);
        let file = d.path().join("s.toml");
        let text = format!("[simulation]\nstop_time = 1\n[algorithm]\nstep = 0.1\n{UNIT_A}[unit.parameters]\nu = 0.0\n{UNIT_B}[[connection]]\nfrom = \"a.y\"\nto = \"b.u\"\n");
        std::fs::write(&file, text).unwrap();
        let sys = System::build(Scenario::load(&file).unwrap()).unwrap_or_else(|e| panic!("{e}"));
        let feeds = |name: &str| sys.units.iter().find(|u| u.name == name).unwrap().output_feedthrough.clone();
        assert_eq!((feeds("a"), feeds("b")), (vec![false], vec![true]));
    }

    const UNIT_A: &str = "[[unit]]\nname = \"a\"\nfmu = \"mini\"\nisolate = true\n";
    const UNIT_B: &str = "[[unit]]\nname = \"b\"\nfmu = \"mini\"\nisolate = true\n";

    #[test]
    fn of_two_errors_the_earlier_pass_reports_first() {
        // Each scenario has two errors; the expected first one is what
        // `cosim check` answered for the same file before `build` was split into
        // passes (the binary built from the one 485-line function, run by hand).
        let d = tempfile::tempdir().unwrap();
        let dir = d.path();
        let missing = "[[unit]]\nname = \"z\"\nfmu = \"nothing.fmu\"\n";
        let cases = [
            // Unit by unit: a bad setting of the first unit before a later unit's FMU fails to load...
            (format!("{UNIT_A}[unit.parameters]\ny = 1.0\n{missing}"), "s.toml:10: `a.y` is an output and cannot be set"),
            // ...and the first unit's FMU before a later unit's setting.
            (format!("{missing}{UNIT_A}[unit.parameters]\ny = 1.0\n"), "s.toml:5: unit `z`: "),
            // A connection's rule before the unconnected inputs and the record patterns.
            (format!("[output]\nrecord = [\"nothing.*\"]\n{UNIT_A}{UNIT_B}[[connection]]\nfrom = \"a.u\"\nto = \"b.u\"\n"), "s.toml:15: `a.u` is an input, not an output"),
            // An unconnected input (its unit's line, 7) before the record patterns.
            (format!("[output]\nrecord = [\"nothing.*\"]\n{UNIT_A}{UNIT_B}[[connection]]\nfrom = \"a.y\"\nto = \"b.u\"\n"), "s.toml:7: input `a.u` ("),
            // A record pattern before [engine] power_loss.
            (format!("[output]\nrecord = [\"nothing.*\"]\n[engine]\npower_loss = [\"*.q\"]\n{UNIT_A}[unit.parameters]\nu = 0.0\n"), "s.toml:5: record pattern `nothing.*` matches no Real variable"),
            // [engine] power_loss before a [[coupling]].
            (format!("[engine]\npower_loss = [\"*.q\"]\n{UNIT_A}[unit.parameters]\nu = 0.0\n[[coupling]]\nforce = \"a\"\nmotion = \"nobody\"\n"), "s.toml:5: [engine] power_loss: `*.q` matches no Real output"),
        ];
        for (sections, expected) in &cases {
            let e = first_error(dir, sections);
            assert!(e.contains(expected), "expected `{expected}` first, got: {e}\nfor:\n{sections}");
        }
    }
}
