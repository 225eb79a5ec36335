//! The couplings (`[[coupling]]`) checked against the resolved units and
//! connections and planned ([`CouplingPlan`]): two declared units, the force
//! unit providing directional derivatives, connected both ways, and the
//! motion unit's `<F_in>__d_<k>` linearisation inputs Real, neither connected
//! nor set, at least one; no pair declared twice.
//!
//! Must never: load, instantiate or call an FMU, or change a unit's plan
//! (`build` marks the coupled forces from the plans returned).

use super::connections::FedInputs;
use super::{a_an, UnitIndex, UnitPlan};
use crate::coupling::{partial_name, CoupledForce, CouplingPlan, Partial};
use crate::fmi::md::{Causality, VarType};
use crate::scenario::{Scenario, ScenarioError};

/// Plan every `[[coupling]]` in scenario order (`units` with their inputs and
/// outputs resolved, `fed` the connected inputs). The first bad coupling is the
/// error, at its line.
pub(super) fn resolve_couplings(scenario: &Scenario, units: &[UnitPlan], index: &UnitIndex, fed: &FedInputs) -> Result<Vec<CouplingPlan>, ScenarioError> {
    let mut couplings: Vec<CouplingPlan> = Vec::new();
    for c in &scenario.couplings {
        let plan = resolve_coupling(&c.force, &c.motion, c.origin.line.unwrap_or(0), units, index, fed)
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
    Ok(couplings)
}

/// Check one `[[coupling]]` against the resolved units and connections and plan it.
/// `fed` maps (unit, input vr, type) to where the connection feeding it is. Errors are
/// messages for the coupling's line.
fn resolve_coupling(
    force: &str,
    motion: &str,
    line: usize,
    units: &[UnitPlan],
    index: &UnitIndex,
    fed: &FedInputs,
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
            if let Some(l) = fed.get(&(mu, v.var_ref(), v.var_type)) {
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
                vr: v.var_ref(),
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
