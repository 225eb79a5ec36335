//! # journal_bearing: the short-width main-bearing unit (thesis model)
//!
//! The thin FMI shell over [`physics`]: variables, parameter checks, and the
//! mapping of inputs to [`physics::evaluate`]. The unit is stateless (a force
//! element): every output is a direct function of the inputs, so `do_step`
//! only evaluates the outputs at the step end.
//!
//! Interface (docs/model.md section 8): inputs `x, y, vx, vy, omega` (journal
//! centre relative to the bushing, its velocity, journal speed) and
//! `oil_temperature` (used only with `use_vogel = true`); outputs `fx, fy,
//! torque, eccentricity_ratio, h_min, attitude_angle, friction_coefficient,
//! power_loss, sommerfeld, asperity_load, film_load, viscosity_used`.
//! `fx, fy` are the forces on the journal; `torque` opposes `omega`.
//!
//! Directional derivatives: of `fx, fy` (film stiffness and damping) exact,
//! from [`physics::force_jacobian`] (the differentiated closed form; the
//! asperity part by a central difference in `eps`), whenever the seed has no
//! `oil_temperature` component and the Jacobian exists (not at the bushing
//! centre, not for a journal at rest without rotation). Otherwise, and for all
//! other outputs: central finite differences of the physics along the seed,
//! with a step of 1e-6 of the natural scale of each input (clearance for
//! positions, `c max(|omega|, 1/s)` and the speed itself for velocities).
//!
//! Nothing is computed twice for the same inputs: the master reads the outputs
//! at a communication point (`compute_outputs`) and asks for the four columns
//! of the interface Jacobian at the same inputs at the next step start. The
//! unit keeps the [`physics::BearingState`] (kinematics and the film's closed
//! form) of its last `compute_outputs` and the Jacobian of its last directional
//! derivative, each keyed on the bit patterns of the six inputs, so the first
//! column costs the film partials only and the other three a look-up. Both are
//! caches of pure functions of the parameters and the inputs: results are the
//! same to the bit with or without them (not serialized; an FMU-state restore
//! keeps the live Jacobian, which is for the inputs the restored state holds
//! after a rejected attempt).
//!
//! Architecture invariant: no physics here, and no `unsafe`.

#![forbid(unsafe_code)]
pub mod physics;
#[cfg(test)]
mod tests;

use fmu_export::{Ctx, ModelSpec, StepOutcome, Store, Unit, UnitError, Vr};
use physics::{BearingOutputs, BearingParams, BearingState};
use serde::{Deserialize, Serialize};
use tribology_fmi::journal::ForceJacobianCache;

tribology_fmi::declare_journal_bearing_variables! {
    parameters {}
    outputs {}
}

/// The short-bearing unit: its parameters (the unit has no state).
#[derive(Debug, Serialize, Deserialize)]
pub struct JournalBearingUnit {
    pub params: BearingParams,
    /// The force Jacobian at the inputs of the last directional derivative. A cache
    /// of a pure function, not state (results never depend on it).
    #[serde(skip)]
    jacobian_cache: ForceJacobianCache,
    /// The [`BearingState`] of the last outputs computed, with the bit patterns of
    /// the six inputs it is for: the master reads the outputs at a communication
    /// point and asks for the Jacobian at the same inputs at the next step start,
    /// which then reuses the kinematics and the film's closed form. A cache of a
    /// pure function, not state.
    #[serde(skip)]
    last_state: Option<([u64; 6], BearingState)>,
}

/// A copy carries the caches with it (they are pure functions of the
/// parameters and the inputs' bits). `clone_from` (the FMU-state save and
/// restore) keeps the destination's Jacobian cache when the parameters are the
/// same: after a rejected attempt the restored unit is asked for the Jacobian
/// at the inputs it was just computed for, which the saved copy does not hold.
impl Clone for JournalBearingUnit {
    fn clone(&self) -> Self {
        JournalBearingUnit { params: self.params.clone(), jacobian_cache: self.jacobian_cache, last_state: self.last_state }
    }

    fn clone_from(&mut self, src: &Self) {
        if self.params != src.params {
            self.params.clone_from(&src.params);
            self.jacobian_cache = src.jacobian_cache;
        }
        self.last_state = src.last_state;
    }
}

/// Read the parameters from the store (no checks).
pub fn params_from_store(store: &Store) -> BearingParams {
    tribology_fmi::journal::read_params(&JOURNAL, store)
}

/// Write the outputs into the store.
pub fn write_outputs(store: &mut Store, o: &BearingOutputs) {
    for (vr, v) in output_values(o) {
        store.set_real(vr, v);
    }
}

/// All outputs with their value references.
pub fn output_values(o: &BearingOutputs) -> [(Vr, f64); 12] {
    tribology_fmi::journal::output_values(&JOURNAL, o)
}

impl JournalBearingUnit {
    /// Outputs for the input vector `[x, y, vx, vy, omega, oil_temperature]`.
    pub fn eval(&self, u: &[f64; 6]) -> BearingOutputs {
        physics::evaluate(&self.params.at_oil_temperature(u[5]), u[0], u[1], u[2], u[3], u[4])
    }

    /// [`physics::force_jacobian`] at the input vector (viscosity as in [`Self::eval`]),
    /// from the kept [`BearingState`] when it is for these inputs (to the bit).
    pub fn force_jacobian(&self, u: &[f64; 6]) -> Option<[[f64; 5]; 2]> {
        let params = self.params.at_oil_temperature(u[5]);
        match &self.last_state {
            Some((key, state)) if *key == u.map(f64::to_bits) => state.force_jacobian(&params),
            _ => physics::force_jacobian(&params, u[0], u[1], u[2], u[3], u[4]),
        }
    }

    /// [`Self::eval`], keeping the state for a Jacobian at the same inputs.
    fn eval_and_keep(&mut self, u: &[f64; 6]) -> BearingOutputs {
        let params = self.params.at_oil_temperature(u[5]);
        let (_, state) = self.last_state.insert((u.map(f64::to_bits), BearingState::new(&params, u[0], u[1], u[2], u[3], u[4])));
        state.outputs(&params)
    }

    fn inputs(store: &Store, dt: f64) -> [f64; 6] {
        INPUTS.map(|vr| store.input_at(vr, dt))
    }
}

impl Unit for JournalBearingUnit {
    fn spec() -> ModelSpec {
        let mut spec = ModelSpec::new(
            "journal_bearing",
            env!("CARGO_CRATE_NAME"),
            "Main journal bearing, Ocvirk short-width bearing under dynamic load with Guembel cavitation and Greenwood-Tripp asperity contact",
            variables(),
        );
        spec.capabilities.provides_directional_derivative = true;
        spec
    }

    fn new(store: &Store, _ctx: &mut Ctx) -> Result<Self, UnitError> {
        let params = params_from_store(store);
        params.validate().map_err(|e| UnitError::parameter(&e.parameter, e.value, &e.reason))?;
        Ok(JournalBearingUnit { params, jacobian_cache: None, last_state: None })
    }

    fn compute_outputs(&mut self, _time: f64, store: &mut Store, _ctx: &mut Ctx) -> Result<(), UnitError> {
        let o = self.eval_and_keep(&Self::inputs(store, 0.0));
        write_outputs(store, &o);
        Ok(())
    }

    fn do_step(&mut self, _time: f64, h: f64, store: &mut Store, _ctx: &mut Ctx) -> Result<StepOutcome, UnitError> {
        let o = self.eval(&Self::inputs(store, h));
        write_outputs(store, &o);
        Ok(StepOutcome::Completed)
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
        let u0 = Self::inputs(store, 0.0);
        let du = fmu_export::seed_on_inputs(&INPUTS, knowns, seed)?;
        // The Jacobian at u0 from the cache when it is for u0 (as
        // tribology_fmi::journal::cached_force_jacobian, looked up in place: the
        // four calls of a step ask at the same inputs); none for a seed along the
        // oil temperature, which it does not cover.
        let jac = if du[5] != 0.0 {
            None
        } else {
            let key = u0.map(f64::to_bits);
            if !matches!(&self.jacobian_cache, Some((k, _)) if *k == key) {
                self.jacobian_cache = Some((key, self.force_jacobian(&u0)));
            }
            self.jacobian_cache.as_ref().and_then(|(_, j)| j.as_ref())
        };
        if tribology_fmi::journal::needs_finite_difference(jac, unknowns, [FX, FY]) {
            let t = tribology::journal::central_difference_step(&u0, self.params.clearance, &du, 1e-6);
            tribology_fmi::journal::central_difference(&u0, &du, t, unknowns, out, |u| output_values(&self.eval(u)))?;
        }
        if let Some(j) = jac {
            tribology_fmi::journal::apply_force_jacobian(j, &du, unknowns, [FX, FY], out);
        }
        Ok(())
    }
}
