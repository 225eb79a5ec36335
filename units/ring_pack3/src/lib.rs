//! # ring_pack3: the three-ring pack with its gas flows
//!
//! The thin FMI shell over [`pack`] (the pack: three rings, each the
//! single-ring physics of `ring_pack`, and the land and groove gas) and
//! [`gas`] (isentropic orifice flow and the implicit integration of the gas
//! pressures). Models, sources and limits are documented there.
//!
//! Interface: the same inputs as `ring_pack` (`u, s, p_gas, a`) and its
//! `friction` output (the sum of the three rings), so a scenario swaps the ring
//! unit by its `fmu =` line. Outputs: `friction`, `power_loss` (pack totals);
//! per ring (`top_`, `second_`, `oil_`): `friction, power_loss, h_min, f_net,
//! p_back, t_contact, lambda, on_lower_flank`; the inter-ring pressures
//! `p_land2`, `p_land3`; the blow-by mass flow into the crankcase `blowby`
//! (kg/s, at the current pressures and flanks; it has spikes shorter than a
//! step where a ring changes flank), `blowby_step_mean` (the mean over the
//! last step) and `blowby_lpm` (`blowby` in l/min at
//! DIN 1343 normal conditions, 1.01325 bar and 0 C); the integrated masses
//! `mass_in` (from the cylinder into the pack), `mass_blowby` (into the
//! crankcase) and `gas_mass` (in the lands and grooves), so that
//! `mass_in - mass_blowby - (gas_mass - gas_mass(0))` is zero to the solver
//! tolerance. `h_min`, `p_max`, `t_contact`, `delta_t` and `f_net` without a
//! prefix are the top ring's (the columns the report reads from `ring_pack`).
//!
//! State: the five gas pressures (second and third land, three grooves), the
//! flanks found at the last gas sub-step, the integrated masses; saved and
//! restored with the FMU state (the unit is serialized whole). `do_step`
//! advances the gas from `time` to `time + h` in sub-steps of at most
//! `max_substep`, deciding the rings' flanks at the start of each (see
//! [`pack::advance`]), with the inputs (`u, s, p_gas, a`) from their
//! derivatives when the master provides them (`canInterpolateInputs`; else
//! held constant), and leaves the outputs to be evaluated when read
//! (`StepOutcome::CompletedOutputsPending`, as `ring_pack`): the rings are
//! algebraic in the inputs and the gas state.
//!
//! Each ring runs `ring_pack`'s default models (average-flow film, friction
//! power as the heat source, no squeeze); the thesis options of `ring_pack`
//! are not offered here (they are the single-ring model's business).
//!
//! Architecture invariant: no physics here, and no `unsafe`.

#![forbid(unsafe_code)]
// `!(x > 0.0)` is deliberate throughout: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod gas;
pub mod pack;
#[cfg(test)]
mod tests;

use fmu_export::{boolean, declare_variables, integer, real, Ctx, ModelSpec, StepOutcome, Store, Unit, UnitError, VarSpec, Vr};
use pack::{PackOutputs, PackParams, PackRing, PackState};
use ring_pack::physics::RingInputs;
use serde::{Deserialize, Serialize};
use tribology_fmi::{BoundaryFrictionVars, ContactModelVars, GreenwoodTrippVars, LinerVars, VogelVars};

/// The parameters of one ring (`<prefix>_tension`, ...).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct RingVars {
    pub tension: Vr,
    pub face_radius: Vr,
    pub height: Vr,
    pub position: Vr,
    pub mass: Vr,
    pub radial_width: Vr,
    pub gap_area: Vr,
    pub side_clearance: Vr,
}

impl RingVars {
    pub const WIDTH: u32 = 8;
    pub const fn at(f: u32) -> Self {
        RingVars { tension: Vr(f), face_radius: Vr(f + 1), height: Vr(f + 2), position: Vr(f + 3), mass: Vr(f + 4), radial_width: Vr(f + 5), gap_area: Vr(f + 6), side_clearance: Vr(f + 7) }
    }
    /// The variables of ring `prefix` with the E6 defaults of `r` and the sources `src`.
    pub fn declare(prefix: &str, r: &PackRing, src: &str) -> Vec<VarSpec> {
        let n = |s: &str| format!("{prefix}_{s}");
        let height = if r.lands > 1 { "axial width of each land (contact width B)" } else { "axial ring height = contact width B" };
        vec![
            real(&n("tension")).parameter().start(r.face.tension).unit("N").describe(&format!("total radial ring tension ({src})")),
            real(&n("face_radius")).parameter().start(r.face.face_radius).unit("m").describe(&format!("face (land) crown radius ({src})")),
            real(&n("height")).parameter().start(r.face.height).unit("m").describe(&format!("{height} ({src})")),
            real(&n("ring_position")).parameter().start(r.face.ring_position).unit("m").describe("ring distance below the crown (liner temperature at s + ring_position)"),
            real(&n("ring_mass")).parameter().start(r.face.ring_mass).unit("kg").describe("ring mass (axial inertia force -m a)"),
            real(&n("radial_width")).parameter().start(r.face.radial_width).unit("m").describe("radial wall width: axial gas-force area 2 pi r w"),
            real(&n("gap_area")).parameter().start(r.gap_area).unit("m2").describe("end gap flow area (> 0)"),
            real(&n("side_clearance")).parameter().start(r.side_clearance).unit("m").describe("axial side clearance in the groove: open flank flow area 2 pi r c"),
        ]
    }
    fn read(&self, store: &Store, r: &mut PackRing) {
        r.face.tension = store.real(self.tension);
        r.face.face_radius = store.real(self.face_radius);
        r.face.height = store.real(self.height);
        r.face.ring_position = store.real(self.position);
        r.face.ring_mass = store.real(self.mass);
        r.face.radial_width = store.real(self.radial_width);
        r.gap_area = store.real(self.gap_area);
        r.side_clearance = store.real(self.side_clearance);
    }
}

/// The outputs of one ring (`<prefix>_friction`, ...).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct RingOutVars {
    pub friction: Vr,
    pub power_loss: Vr,
    pub h_min: Vr,
    pub f_net: Vr,
    pub p_back: Vr,
    pub t_contact: Vr,
    pub lambda: Vr,
    pub on_lower_flank: Vr,
}

impl RingOutVars {
    pub const WIDTH: u32 = 8;
    pub const fn at(f: u32) -> Self {
        RingOutVars { friction: Vr(f), power_loss: Vr(f + 1), h_min: Vr(f + 2), f_net: Vr(f + 3), p_back: Vr(f + 4), t_contact: Vr(f + 5), lambda: Vr(f + 6), on_lower_flank: Vr(f + 7) }
    }
    pub fn declare(prefix: &str) -> Vec<VarSpec> {
        let n = |s: &str| format!("{prefix}_{s}");
        vec![
            real(&n("friction")).output().unit("N").describe("this ring's axial friction force on the piston along +Y"),
            real(&n("power_loss")).output().unit("W").describe("this ring's friction power"),
            real(&n("h_min")).output().unit("m").describe("this ring's mean gap at the minimum section"),
            real(&n("f_net")).output().unit("N").describe("this ring's net radial load: tension + groove gas force"),
            real(&n("p_back")).output().unit("Pa").describe("gas pressure behind this ring (its groove)"),
            real(&n("t_contact")).output().unit("K").describe("this ring's contact temperature"),
            real(&n("lambda")).output().describe("this ring's film parameter h_min / sigma"),
            boolean(&n("on_lower_flank")).output().describe("this ring sits on its lower groove flank"),
        ]
    }
}

fn defaults() -> PackParams {
    PackParams::default()
}

declare_variables! {
    pub fn variables;
    TOP: RingVars = RingVars::declare("top", &defaults().rings[0], "thesis Table 5.10");
    SECOND: RingVars = RingVars::declare("second", &defaults().rings[1], "assumption, e6_data::ring_pack");
    OIL: RingVars = RingVars::declare("oil", &defaults().rings[2], "assumption, e6_data::ring_pack");
    RING_RADIUS = real("ring_radius").parameter().start(e6_data::ring::RADIUS).unit("m").describe("mean ring radius, all rings (thesis Table 5.10)");
    ROUGHNESS: GreenwoodTrippVars = GreenwoodTrippVars::declare(e6_data::ring::SIGMA, "composite RMS roughness ring/liner, all rings (assumed: 0.4 um, thesis sec. 4.1)");
    LINER: LinerVars = LinerVars::declare();
    VOGEL: VogelVars = VogelVars::declare();
    BOUNDARY: BoundaryFrictionVars = BoundaryFrictionVars::declare();
    MODELS: ContactModelVars = ContactModelVars::declare("face");
    E_LINER = real("e_liner").parameter().start(e6_data::skirt::E_LINER).unit("Pa").describe("Young's modulus of the liner");
    NU_LINER = real("nu_liner").parameter().start(e6_data::skirt::NU_LINER).describe("Poisson's ratio of the liner");
    E_RING = real("e_ring").parameter().start(e6_data::ring::E_RING).unit("Pa").describe("Young's modulus of the rings (assumed steel)");
    NU_RING = real("nu_ring").parameter().start(e6_data::ring::NU_RING).describe("Poisson's ratio of the rings");
    THERMAL_LOOP = boolean("thermal_loop").parameter().start_bool(true).describe("thermal loop of each ring on (thesis eqs 4.63, 4.66, 4.67)");
    MAX_ITERATIONS = integer("max_iterations").parameter().start_int(50).describe("iteration cap of each ring's thermal loop");
    P_CRANKCASE = real("p_crankcase").parameter().start(e6_data::engine::P_CRANKCASE).unit("Pa").describe("crankcase pressure (below the oil ring; initial pressure of the lands and grooves)");
    LAND2_VOLUME = real("land2_volume").parameter().start(e6_data::ring_pack::LAND2_VOLUME).unit("m3").describe("second land gas volume, top ring to second ring (assumption, e6_data)");
    LAND3_VOLUME = real("land3_volume").parameter().start(e6_data::ring_pack::LAND3_VOLUME).unit("m3").describe("third land gas volume, second ring to oil ring (assumption, e6_data)");
    GROOVE_VOLUME = real("groove_volume").parameter().start(e6_data::ring_pack::GROOVE_VOLUME).unit("m3").describe("gas volume behind each ring in its groove (assumption, e6_data)");
    OIL_DRAIN_AREA = real("oil_drain_area").parameter().start(e6_data::ring_pack::OIL_DRAIN_AREA).unit("m2").describe("drain area from the oil ring groove to the crankcase");
    DISCHARGE = real("discharge_coefficient").parameter().start(e6_data::ring_pack::DISCHARGE_COEFFICIENT).describe("discharge coefficient of the gaps and flank clearances");
    GAS_TEMPERATURE = real("gas_temperature").parameter().start(e6_data::ring_pack::GAS_TEMPERATURE).unit("K").describe("temperature of the isothermal land and groove gas");
    GAS_CONSTANT = real("gas_constant").parameter().start(e6_data::ring_pack::GAS_CONSTANT).unit("J/(kg.K)").describe("specific gas constant of the land gas");
    GAMMA = real("gamma").parameter().start(e6_data::ring_pack::GAMMA).describe("ratio of specific heats of the land gas");
    MAX_SUBSTEP = real("max_substep").parameter().start(1e-5).unit("s").describe("longest backward Euler sub-step of the gas");
    U = real("u").input().start(0.0).unit("m/s").describe("piston axial velocity, + towards the head");
    S = real("s").input().start(0.0).unit("m").describe("piston distance below TDC");
    P_GAS = real("p_gas").input().start(1.01325e5).unit("Pa").describe("cylinder gas pressure (absolute)");
    A = real("a").input().start(0.0).unit("m/s2").describe("piston axial acceleration, + towards the head (crank_train piston_a)");
    FRICTION = real("friction").output().unit("N").describe("axial friction force of the three rings on the piston along +Y (opposes u)");
    POWER_LOSS = real("power_loss").output().unit("W").describe("friction power of the three rings");
    TOP_OUT: RingOutVars = RingOutVars::declare("top");
    SECOND_OUT: RingOutVars = RingOutVars::declare("second");
    OIL_OUT: RingOutVars = RingOutVars::declare("oil");
    P_LAND2 = real("p_land2").output().unit("Pa").describe("second land gas pressure (between the top and the second ring)");
    P_LAND3 = real("p_land3").output().unit("Pa").describe("third land gas pressure (between the second and the oil ring)");
    BLOWBY = real("blowby").output().unit("kg/s").describe("blow-by mass flow into the crankcase (oil ring gap, lower flank, groove drain)");
    BLOWBY_STEP_MEAN = real("blowby_step_mean").output().unit("kg/s").describe("blow-by mass flow averaged over the last step (mass into the crankcase / step length); for cycle means use mass_blowby");
    BLOWBY_LPM = real("blowby_lpm").output().unit("l/min").describe("blow-by at DIN 1343 normal conditions (1.01325 bar, 0 C)");
    INFLOW = real("inflow").output().unit("kg/s").describe("gas mass flow from the cylinder into the pack (top ring gap and upper flank)");
    MASS_IN = real("mass_in").output().unit("kg").describe("gas mass from the cylinder into the pack since the start");
    MASS_BLOWBY = real("mass_blowby").output().unit("kg").describe("gas mass into the crankcase since the start");
    GAS_MASS = real("gas_mass").output().unit("kg").describe("gas mass in the lands and grooves");
    H_MIN = real("h_min").output().unit("m").describe("top ring mean gap at the minimum section (as ring_pack's h_min)");
    P_MAX = real("p_max").output().unit("Pa").describe("top ring peak hydrodynamic film pressure");
    T_CONTACT = real("t_contact").output().unit("K").describe("top ring contact temperature");
    DELTA_T = real("delta_t").output().unit("K").describe("top ring temperature rise of eq. 4.63");
    F_NET = real("f_net").output().unit("N").describe("top ring net radial load");
    CONVERGED = boolean("converged").output().describe("every ring's thermal loop converged");
}

/// The inputs in declaration order.
pub const INPUTS: [Vr; 4] = [U, S, P_GAS, A];

/// The three-ring pack unit: parameters and the gas state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RingPack3Unit {
    pub params: PackParams,
    pub state: PackState,
}

/// Read the parameters from the store.
pub fn params_from_store(store: &Store) -> PackParams {
    let mut p = PackParams::default();
    for (vars, r) in [TOP, SECOND, OIL].iter().zip(p.rings.iter_mut()) {
        vars.read(store, r);
        let f = &mut r.face;
        f.ring_radius = store.real(RING_RADIUS);
        ROUGHNESS.read(store, &mut f.gt);
        f.gt.set_materials(store.real(E_LINER), store.real(NU_LINER), store.real(E_RING), store.real(NU_RING));
        let models = MODELS.read(store);
        (f.gt.functions, f.asperity_model, f.shear) = (models.functions, models.asperity, models.shear);
        f.liner = LINER.read(store);
        f.oil.vogel = VOGEL.read(store);
        f.boundary = BOUNDARY.read(store);
        f.thermal_loop = store.boolean(THERMAL_LOOP);
        f.max_iterations = store.integer(MAX_ITERATIONS).max(0) as u32;
        f.p_crankcase = store.real(P_CRANKCASE);
    }
    p.land_volumes = [store.real(LAND2_VOLUME), store.real(LAND3_VOLUME)];
    p.groove_volumes = [store.real(GROOVE_VOLUME); 3];
    p.oil_drain_area = store.real(OIL_DRAIN_AREA);
    p.discharge_coefficient = store.real(DISCHARGE);
    p.gas.temperature = store.real(GAS_TEMPERATURE);
    p.gas.r = store.real(GAS_CONSTANT);
    p.gas.gamma = store.real(GAMMA);
    p.max_substep = store.real(MAX_SUBSTEP);
    p.p_crankcase = store.real(P_CRANKCASE);
    p
}

impl RingPack3Unit {
    fn inputs(store: &Store) -> RingInputs {
        RingInputs { u: store.real(U), s: store.real(S), p_gas: store.real(P_GAS), a: store.real(A) }
    }

    fn write(&self, store: &mut Store, o: &PackOutputs) {
        let std = e6_data::ring_pack::STANDARD_PRESSURE;
        let t_std = e6_data::ring_pack::STANDARD_TEMPERATURE;
        let top = &o.rings[0].land;
        let vals = [
            (FRICTION, o.friction),
            (POWER_LOSS, o.power_loss),
            (P_LAND2, o.p_land2),
            (P_LAND3, o.p_land3),
            (BLOWBY, o.blowby),
            (BLOWBY_LPM, pack::standard_litres_per_minute(&self.params.gas, o.blowby, std, t_std)),
            (INFLOW, o.inflow),
            (BLOWBY_STEP_MEAN, self.state.last_step_blowby),
            (MASS_IN, self.state.mass_in),
            (MASS_BLOWBY, self.state.mass_blowby),
            (GAS_MASS, self.state.gas_mass(&self.params)),
            (H_MIN, top.h_min),
            (P_MAX, top.p_max),
            (T_CONTACT, top.t_contact),
            (DELTA_T, top.delta_t),
            (F_NET, o.rings[0].f_net),
        ];
        for (vr, v) in vals {
            store.set_real(vr, v);
        }
        for (vars, r) in [TOP_OUT, SECOND_OUT, OIL_OUT].iter().zip(&o.rings) {
            store.set_real(vars.friction, r.friction);
            store.set_real(vars.power_loss, r.power_loss);
            store.set_real(vars.h_min, r.land.h_min);
            store.set_real(vars.f_net, r.f_net);
            store.set_real(vars.p_back, r.p_back);
            store.set_real(vars.t_contact, r.land.t_contact);
            store.set_real(vars.lambda, r.land.lambda);
            store.set_boolean(vars.on_lower_flank, r.on_lower_flank);
        }
        store.set_boolean(CONVERGED, o.rings.iter().all(|r| r.land.converged));
    }
}

impl Unit for RingPack3Unit {
    fn spec() -> ModelSpec {
        let mut spec = ModelSpec::new(
            "ring_pack3",
            env!("CARGO_CRATE_NAME"),
            "Three-ring pack (top, second, twin-land oil control ring; each the ring_pack physics) with the land and groove gas: isentropic orifice flow through the gaps and flanks, inter-ring pressures, blow-by",
            variables(),
        );
        // The rings are evaluated at every gas sub-step inside a step: with the
        // input derivatives they see the kinematics and the cylinder pressure of
        // that instant, not those of the step start.
        spec.capabilities.can_interpolate_inputs = true;
        spec
    }

    fn new(store: &Store, _ctx: &mut Ctx) -> Result<Self, UnitError> {
        let params = params_from_store(store);
        params.validate().map_err(|e| UnitError::parameter(&e.parameter, e.value, &e.reason))?;
        let state = PackState::initial(&params);
        Ok(RingPack3Unit { params, state })
    }

    fn compute_outputs(&mut self, time: f64, store: &mut Store, ctx: &mut Ctx) -> Result<(), UnitError> {
        // A function of the gas state and the inputs (the flanks are decided
        // again at every gas sub-step of `do_step`): repeated evaluations agree.
        let o = pack::evaluate(&self.params, &self.state, &Self::inputs(store));
        self.write(store, &o);
        if let Some((k, r)) = o.rings.iter().enumerate().find(|(_, r)| !r.land.converged) {
            ctx.warn(format!("ring_pack3: {} ring's thermal loop not converged at t = {time} s (h_min = {} m); outputs are those of the last pass", pack::RING_NAMES[k], r.land.h_min));
        }
        Ok(())
    }

    fn do_step(&mut self, _time: f64, h: f64, store: &mut Store, ctx: &mut Ctx) -> Result<StepOutcome, UnitError> {
        let before = self.state.unconverged;
        let inputs_at = |t: f64| RingInputs { u: store.input_at(U, t), s: store.input_at(S, t), p_gas: store.input_at(P_GAS, t).max(0.0), a: store.input_at(A, t) };
        pack::advance(&self.params, &mut self.state, &inputs_at, h);
        if self.state.unconverged > before {
            ctx.warn(format!("ring_pack3: {} gas sub-steps fell back to an explicit step (Newton did not converge)", self.state.unconverged - before));
        }
        Ok(StepOutcome::CompletedOutputsPending)
    }
}
