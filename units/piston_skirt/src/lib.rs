//! # piston_skirt: the thesis four-point piston-skirt unit
//!
//! The thin FMI shell over [`physics`] (model, sources and sign conventions are
//! documented there). The unit has no physical state (a force element; only a
//! derivative cache, below): every output is
//! a direct function of the inputs, so `do_step` has nothing to advance and
//! returns `StepOutcome::CompletedOutputsPending`: the outputs are evaluated
//! once, when read, with the inputs at the step end.
//!
//! Interface (docs/model.md section 8): inputs `e_top, e_bot, de_top, de_bot,
//! u, s`; outputs `f_tt, f_ta, f_bt, f_ba, friction, h_tt, h_ta, h_bt, h_ba,
//! power_loss`, plus `friction_coefficient, friction_viscous, friction_boundary,
//! viscosity, asperity_load, lateral_force, p_max, h_min`.
//!
//! How the crank train applies the forces: `f_*` are magnitudes of normal forces
//! on the piston pushing it away from their wall; thrust (+X) side forces act
//! along -X. Lateral force on the piston at the top edge `f_ta - f_tt`, at the
//! bottom edge `f_ba - f_bt` (`lateral_force` is their sum); `friction` acts
//! along +Y on the piston (it opposes `u`).
//!
//! Directional derivatives (`provides_directional_derivative = true`). The
//! master's interface coupling asks at every macro step start for one column
//! per known (`e_top, e_bot, de_top, de_bot`, unit seed) of the four normal
//! forces, at the inputs whose outputs it has just read. Served as follows:
//!
//! - **Fast outputs** `f_tt, f_ta, f_bt, f_ba, lateral_force, asperity_load`:
//!   `J . seed` with the analytic 4x6 Jacobian of [`physics::derivatives`]
//!   (each force depends on its own film, squeeze velocity, `u` and `s` only:
//!   16 structural zeros, exact; the hydrodynamic part by implicit
//!   differentiation of the closed-form line-contact solution, the asperity part
//!   by `dF_5/2/dlambda = -5/2 F_3/2`). Agrees with Richardson differences of the
//!   full evaluation to better than 1e-8 relative wherever those differences are
//!   themselves accurate (tests); the old central difference was good to ~1e-6.
//!   `h_tt .. h_ba` are exactly linear (`-+1` on their edge's `e`).
//! - **Other outputs** (`friction`, `power_loss`, `p_max`, `h_min`, ...): central
//!   difference of the full evaluation along the seed, step 1e-6 of each
//!   input's natural scale (clearance for `e_*`, `max(|de|, 1 mm/s)` for `de_*`,
//!   `max(|u|, 1 m/s)`, stroke for `s`), one pair of evaluations for all of them.
//! - Any knowns (all six inputs, repeated knowns add their seeds), any seed; a
//!   zero seed returns zeros; unknowns that are not outputs or knowns that are not
//!   inputs are an error.
//! - Kinks: `d/du` at `u = 0` is 0 (the forces are even in `u`); `d/ds` uses the
//!   liner profile's interior slope on `[0, stroke]` and 0 outside.
//!
//! **Cache.** The unit keeps, keyed by the bit patterns of the six inputs, the
//! outputs and the four points' line-contact states of the last evaluation
//! (`compute_outputs`) and the Jacobian built from them by the first derivative
//! call. The master's four calls per step therefore cost one Jacobian (no
//! Reynolds solve: the states of the output evaluation are reused) instead of
//! eight full evaluations, and a second read of the outputs at the same inputs
//! (the shell marks them stale after every step and every input set, even to
//! the same values) writes the cached outputs instead of solving the four
//! contacts again. Why it is safe: every cached value is a
//! pure function of the parameters and of the key (the states are the very
//! numbers the evaluation used; the Jacobian from cached states is bit-identical
//! to one solved from scratch, tested), any other input bits discard the cache,
//! and the cache is a field of the unit, so it is cloned and postcard-serialized
//! with the FMU state: restore and rollback give bit-identical results whether
//! the restored cache is warm, cold or from another point (tested).
//!
//! The 2-D alternative (Reynolds over the skirt surface) would keep this
//! interface: it replaces [`physics::contact`].
//!
//! Architecture invariant: no physics here, and no `unsafe`.

#![forbid(unsafe_code)]
// `!(x > 0.0)` is deliberate throughout: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod physics;
#[cfg(test)]
mod tests;

use fmu_export::{declare_variables, real, seed_on_inputs, Ctx, ModelSpec, StepOutcome, Store, Unit, UnitError, Vr};
use physics::{HydroState, SkirtInputs, SkirtJacobian, SkirtOutputs, SkirtParams};
use serde::{Deserialize, Serialize};
use tribology_fmi::{BoundaryFrictionVars, ContactModelVars, GreenwoodTrippVars, LinerVars, VogelVars};

declare_variables! {
    pub fn variables;
    CLEARANCE = real("clearance").parameter().start(e6_data::skirt::CLEARANCE).unit("m").describe("radial skirt clearance c (assumed, docs/model.md sec. 2)");
    WIDTH = real("width").parameter().start(e6_data::skirt::WIDTH).unit("m").describe("contact width b, circumferential (thesis Table 5.8)");
    LENGTH = real("length").parameter().start(e6_data::skirt::LENGTH).unit("m").describe("contact length L, axial (thesis Table 5.8)");
    RADIUS = real("radius").parameter().start(e6_data::skirt::RADIUS).unit("m").describe("profile radius R of each contact (thesis Table 5.8)");
    ROUGHNESS: GreenwoodTrippVars = GreenwoodTrippVars::declare(e6_data::skirt::SIGMA, "composite RMS roughness (thesis Table 5.9)");
    LINER: LinerVars = LinerVars::declare();
    E_LINER = real("e_liner").parameter().start(e6_data::skirt::E_LINER).unit("Pa").describe("Young's modulus of the liner");
    NU_LINER = real("nu_liner").parameter().start(e6_data::skirt::NU_LINER).describe("Poisson's ratio of the liner");
    E_PISTON = real("e_piston").parameter().start(e6_data::skirt::E_PISTON).unit("Pa").describe("Young's modulus of the piston");
    NU_PISTON = real("nu_piston").parameter().start(e6_data::skirt::NU_PISTON).describe("Poisson's ratio of the piston");
    BOUNDARY: BoundaryFrictionVars = BoundaryFrictionVars::declare();
    VOGEL: VogelVars = VogelVars::declare();
    LAMBDA_BOUNDARY = real("lambda_boundary").parameter().start(3.0).describe("boundary friction is added below this film parameter");
    H_FLOOR = real("h_floor").parameter().start(1e-7).unit("m").describe("softplus floor scale of the hydrodynamic film (films <= 0: asperities carry the load)");
    U_REG = real("u_reg").parameter().start(1e-3).unit("m/s").describe("regularisation speed of the boundary friction direction");
    MODELS: ContactModelVars = ContactModelVars::declare("area");
    E_TOP = real("e_top").input().start(0.0).unit("m").describe("lateral displacement of the top skirt edge, + towards thrust (+X)");
    E_BOT = real("e_bot").input().start(0.0).unit("m").describe("lateral displacement of the bottom skirt edge, + towards thrust (+X)");
    DE_TOP = real("de_top").input().start(0.0).unit("m/s").describe("velocity of the top skirt edge, +X");
    DE_BOT = real("de_bot").input().start(0.0).unit("m/s").describe("velocity of the bottom skirt edge, +X");
    U = real("u").input().start(0.0).unit("m/s").describe("piston axial velocity, + towards the head");
    S = real("s").input().start(0.0).unit("m").describe("piston distance below TDC (liner temperature)");
    F_TT = real("f_tt").output().unit("N").describe("normal force on the piston at top thrust (pushes it to -X)");
    F_TA = real("f_ta").output().unit("N").describe("normal force on the piston at top anti-thrust (pushes it to +X)");
    F_BT = real("f_bt").output().unit("N").describe("normal force on the piston at bottom thrust (pushes it to -X)");
    F_BA = real("f_ba").output().unit("N").describe("normal force on the piston at bottom anti-thrust (pushes it to +X)");
    FRICTION = real("friction").output().unit("N").describe("axial friction force on the piston along +Y (opposes u)");
    H_TT = real("h_tt").output().unit("m").describe("film at top thrust c - e_top").depends_on(&["e_top"]);
    H_TA = real("h_ta").output().unit("m").describe("film at top anti-thrust c + e_top").depends_on(&["e_top"]);
    H_BT = real("h_bt").output().unit("m").describe("film at bottom thrust c - e_bot").depends_on(&["e_bot"]);
    H_BA = real("h_ba").output().unit("m").describe("film at bottom anti-thrust c + e_bot").depends_on(&["e_bot"]);
    POWER_LOSS = real("power_loss").output().unit("W").describe("friction power -friction*u");
    FRICTION_COEFFICIENT = real("friction_coefficient").output().describe("|friction| / sum of normal forces");
    FRICTION_VISCOUS = real("friction_viscous").output().unit("N").describe("viscous (Newtonian/Eyring) part of friction");
    FRICTION_BOUNDARY = real("friction_boundary").output().unit("N").describe("boundary (asperity) part of friction");
    VISCOSITY = real("viscosity").output().unit("Pa.s").describe("viscosity at the liner temperature at s").depends_on(&["s"]);
    ASPERITY_LOAD = real("asperity_load").output().unit("N").describe("sum of the four asperity loads");
    LATERAL_FORCE = real("lateral_force").output().unit("N").describe("net lateral force on the piston, +X");
    P_MAX = real("p_max").output().unit("Pa").describe("highest film pressure of the four points");
    H_MIN = real("h_min").output().unit("m").describe("smallest of the four films").depends_on(&["e_top", "e_bot"]);
}

/// The liner temperature at TDC (named for direct access).
pub const T_LINER_TDC: Vr = LINER.t_tdc;

/// The inputs in declaration order.
pub const INPUTS: [Vr; 6] = [E_TOP, E_BOT, DE_TOP, DE_BOT, U, S];

/// The skirt unit: its parameters (no physical state) and the derivative cache.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PistonSkirtUnit {
    pub params: SkirtParams,
    /// Results of the last evaluation / Jacobian, keyed by the exact input bits
    /// (module docs: a pure function of the parameters and the key, so it can
    /// never change a result; it is serialized with the unit anyway).
    cache: DerivativeCache,
}

/// The derivative cache of [`PistonSkirtUnit`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
struct DerivativeCache {
    /// Bit patterns of `[e_top, e_bot, de_top, de_bot, u, s]` the entries below belong to.
    key: Option<[u64; 6]>,
    /// The outputs of the evaluation at `key` (a read at the same inputs, e.g.
    /// after a step that changed none, writes them again instead of re-solving).
    outputs: Option<SkirtOutputs>,
    /// The four points' hydrodynamic states of the evaluation at `key`.
    states: Option<[HydroState; 4]>,
    /// The Jacobian at `key`.
    jacobian: Option<SkirtJacobian>,
}

/// Read the parameters from the store.
pub fn params_from_store(store: &Store) -> SkirtParams {
    let mut p = SkirtParams {
        clearance: store.real(CLEARANCE),
        width: store.real(WIDTH),
        length: store.real(LENGTH),
        radius: store.real(RADIUS),
        lambda_boundary: store.real(LAMBDA_BOUNDARY),
        h_floor: store.real(H_FLOOR),
        u_reg: store.real(U_REG),
        ..SkirtParams::default()
    };
    ROUGHNESS.read(store, &mut p.gt);
    p.gt.set_materials(store.real(E_LINER), store.real(NU_LINER), store.real(E_PISTON), store.real(NU_PISTON));
    let models = MODELS.read(store);
    (p.gt.functions, p.asperity_model, p.shear) = (models.functions, models.asperity, models.shear);
    p.liner = LINER.read(store);
    p.boundary = BOUNDARY.read(store);
    p.vogel = VOGEL.read(store);
    p
}

/// All outputs with their value references.
pub fn output_values(o: &SkirtOutputs) -> [(Vr, f64); 18] {
    let c = &o.contacts;
    [
        (F_TT, c[0].normal_force),
        (F_TA, c[1].normal_force),
        (F_BT, c[2].normal_force),
        (F_BA, c[3].normal_force),
        (FRICTION, o.friction),
        (H_TT, c[0].h),
        (H_TA, c[1].h),
        (H_BT, c[2].h),
        (H_BA, c[3].h),
        (POWER_LOSS, o.power_loss),
        (FRICTION_COEFFICIENT, o.friction_coefficient),
        (FRICTION_VISCOUS, o.friction_viscous),
        (FRICTION_BOUNDARY, o.friction_boundary),
        (VISCOSITY, o.viscosity),
        (ASPERITY_LOAD, o.asperity_load),
        (LATERAL_FORCE, o.lateral_force),
        (P_MAX, o.p_max),
        (H_MIN, o.h_min),
    ]
}

/// An output whose directional derivative comes from the analytic Jacobian.
#[derive(Clone, Copy, Debug, PartialEq)]
enum FastRow {
    /// Normal force of point k (tt, ta, bt, ba).
    Force(usize),
    /// Film of point k: `c -+ e`, exactly linear.
    Film(usize),
    /// `f_ta + f_ba - f_tt - f_bt`.
    Lateral,
    /// Sum of the asperity loads.
    Asperity,
}

fn fast_row(vr: Vr) -> Option<FastRow> {
    Some(match vr {
        F_TT => FastRow::Force(0),
        F_TA => FastRow::Force(1),
        F_BT => FastRow::Force(2),
        F_BA => FastRow::Force(3),
        H_TT => FastRow::Film(0),
        H_TA => FastRow::Film(1),
        H_BT => FastRow::Film(2),
        H_BA => FastRow::Film(3),
        LATERAL_FORCE => FastRow::Lateral,
        ASPERITY_LOAD => FastRow::Asperity,
        _ => return None,
    })
}

/// `row . dx` of the analytic Jacobian `j` for a fast output.
fn fast_derivative(j: &SkirtJacobian, row: FastRow, dx: &[f64; 6]) -> f64 {
    let dot = |r: &[f64; 6]| r.iter().zip(dx).map(|(a, b)| a * b).sum::<f64>();
    match row {
        FastRow::Force(k) => dot(&j.normal_force[k]),
        // h_tt = c - e_top, h_ta = c + e_top, h_bt = c - e_bot, h_ba = c + e_bot.
        FastRow::Film(k) => [-1.0, 1.0, -1.0, 1.0][k] * dx[k / 2],
        FastRow::Lateral => {
            let f = &j.normal_force;
            dot(&f[1]) + dot(&f[3]) - dot(&f[0]) - dot(&f[2])
        }
        FastRow::Asperity => dot(&j.asperity_load),
    }
}

impl PistonSkirtUnit {
    /// A unit with these parameters and an empty cache.
    pub fn with_params(params: SkirtParams) -> Self {
        PistonSkirtUnit { params, cache: DerivativeCache::default() }
    }

    /// Outputs for the input vector `[e_top, e_bot, de_top, de_bot, u, s]`.
    pub fn eval(&self, x: &[f64; 6]) -> SkirtOutputs {
        physics::evaluate(&self.params, &to_inputs(x))
    }

    /// The analytic Jacobian at `x` (cached by the exact input bits).
    pub fn jacobian(&mut self, x: &[f64; 6]) -> SkirtJacobian {
        *self.cached_jacobian(x)
    }

    /// [`Self::jacobian`] by reference into the cache (the four calls of a step
    /// read it without copying it): built on the first call at `x` from the
    /// cached states of the evaluation there, or from states solved here.
    fn cached_jacobian(&mut self, x: &[f64; 6]) -> &SkirtJacobian {
        let key = x.map(f64::to_bits);
        if self.cache.key != Some(key) {
            self.cache = DerivativeCache { key: Some(key), ..DerivativeCache::default() };
        }
        let (params, states) = (&self.params, &mut self.cache.states);
        self.cache.jacobian.get_or_insert_with(|| {
            let i = to_inputs(x);
            let st = *states.get_or_insert_with(|| physics::derivatives::hydro_states(params, &i));
            physics::jacobian(params, &i, Some(&st))
        })
    }

    /// Forget the cached evaluation and Jacobian (results never depend on it).
    pub fn clear_cache(&mut self) {
        self.cache = DerivativeCache::default();
    }

    /// Whether a Jacobian is cached for exactly the inputs `x`.
    pub fn has_cached_jacobian(&self, x: &[f64; 6]) -> bool {
        self.cache.key == Some(x.map(f64::to_bits)) && self.cache.jacobian.is_some()
    }

    /// Whether the outputs are cached for exactly the inputs `x`.
    pub fn has_cached_outputs(&self, x: &[f64; 6]) -> bool {
        self.cache.key == Some(x.map(f64::to_bits)) && self.cache.outputs.is_some()
    }

    fn inputs(store: &Store) -> [f64; 6] {
        INPUTS.map(|vr| store.real(vr))
    }

    fn write(store: &mut Store, o: &SkirtOutputs) {
        for (vr, v) in output_values(o) {
            store.set_real(vr, v);
        }
    }
}

fn to_inputs(x: &[f64; 6]) -> SkirtInputs {
    SkirtInputs { e_top: x[0], e_bot: x[1], de_top: x[2], de_bot: x[3], u: x[4], s: x[5] }
}

impl Unit for PistonSkirtUnit {
    fn spec() -> ModelSpec {
        let mut spec = ModelSpec::new(
            "piston_skirt",
            env!("CARGO_CRATE_NAME"),
            "Piston skirt, thesis four-point model: parabolic line contacts (1-D Reynolds, sliding + squeeze, Reynolds exit), Greenwood-Tripp asperity contact, viscous/Eyring and boundary friction",
            variables(),
        );
        spec.capabilities.provides_directional_derivative = true;
        spec
    }

    fn new(store: &Store, _ctx: &mut Ctx) -> Result<Self, UnitError> {
        let params = params_from_store(store);
        params.validate().map_err(|e| UnitError::parameter(&e.parameter, e.value, &e.reason))?;
        Ok(PistonSkirtUnit::with_params(params))
    }

    fn compute_outputs(&mut self, _time: f64, store: &mut Store, _ctx: &mut Ctx) -> Result<(), UnitError> {
        let x = Self::inputs(store);
        let key = x.map(f64::to_bits);
        if self.cache.key == Some(key) {
            if let Some(o) = self.cache.outputs {
                Self::write(store, &o);
                return Ok(());
            }
        } else {
            self.cache = DerivativeCache { key: Some(key), ..DerivativeCache::default() };
        }
        let (o, states) = physics::evaluate_with_states(&self.params, &to_inputs(&x));
        self.cache.outputs = Some(o);
        self.cache.states = Some(states);
        Self::write(store, &o);
        Ok(())
    }

    /// Stateless: nothing to advance; the outputs are evaluated when read, with
    /// the inputs the master sets at the step end (one evaluation per step).
    fn do_step(&mut self, _time: f64, _h: f64, _store: &mut Store, _ctx: &mut Ctx) -> Result<StepOutcome, UnitError> {
        Ok(StepOutcome::CompletedOutputsPending)
    }

    fn directional_derivative(
        &mut self,
        _time: f64,
        store: &mut Store,
        unknowns: &[Vr],
        knowns: &[Vr],
        seed: &[f64],
        out: &mut [f64],
        _ctx: &mut Ctx,
    ) -> Result<(), UnitError> {
        let x0 = Self::inputs(store);
        let dx = seed_on_inputs(&INPUTS, knowns, seed)?;
        let mut slow = false;
        for &vr in unknowns {
            if fast_row(vr).is_none() {
                if !output_values(&SkirtOutputs::default()).iter().any(|(v, _)| *v == vr) {
                    return Err(UnitError::Other(format!("directional derivative: value reference {} is not an output", vr.0)));
                }
                slow = true;
            }
        }
        if dx.iter().all(|&d| d == 0.0) {
            out.iter_mut().for_each(|o| *o = 0.0);
            return Ok(());
        }
        let fast = unknowns.iter().any(|&vr| fast_row(vr).is_some());
        // The other outputs (friction, power loss, p_max, ...): central difference
        // of the full evaluation along the seed (one pair for all of them).
        let fd = if slow {
            let t = fd_step(&x0, &self.params, &dx);
            let (mut xp, mut xm) = (x0, x0);
            for i in 0..6 {
                xp[i] += t * dx[i];
                xm[i] -= t * dx[i];
            }
            Some((output_values(&self.eval(&xp)), output_values(&self.eval(&xm)), t))
        } else {
            None
        };
        let j = if fast { Some(self.cached_jacobian(&x0)) } else { None };
        for (o, &vr) in out.iter_mut().zip(unknowns) {
            // (j is Some whenever a fast row is asked for, fd whenever a slow one is.)
            *o = match fast_row(vr) {
                Some(row) => j.map_or(0.0, |j| fast_derivative(j, row, &dx)),
                None => fd.as_ref().map_or(0.0, |(op, om, t)| match op.iter().position(|(v, _)| *v == vr) {
                    Some(i) if *t > 0.0 => (op[i].1 - om[i].1) / (2.0 * t),
                    _ => 0.0,
                }),
            };
        }
        Ok(())
    }
}

/// Central-difference step along `dx`: no component moves by more than 1e-6 of its natural scale.
pub fn fd_step(x0: &[f64; 6], p: &SkirtParams, dx: &[f64; 6]) -> f64 {
    let scales = [p.clearance, p.clearance, x0[2].abs().max(1e-3), x0[3].abs().max(1e-3), x0[4].abs().max(1.0), p.liner.stroke];
    let mut t = f64::INFINITY;
    for i in 0..6 {
        if dx[i] != 0.0 {
            t = t.min(1e-6 * scales[i] / dx[i].abs());
        }
    }
    if t.is_finite() {
        t
    } else {
        0.0
    }
}
