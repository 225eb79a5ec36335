//! # journal_bearing_fd: the finite-width main-bearing unit (2-D Reynolds)
//!
//! The thin FMI shell over [`physics`]: variables, parameter checks, and the
//! mapping of inputs to [`physics::evaluate`]. Same variable interface as
//! `journal_bearing` (swap by changing the `fmu =` line), plus the grid
//! (`n_theta`, `n_z`) and solver settings. The outputs are direct functions of
//! the inputs; the only thing kept between calls is the pressure field used as
//! the warm start of the next solve. It is part of the unit struct, so FMU
//! state save/restore (postcard) restores it and a rollback is exact.
//!
//! Interface (docs/model.md section 8): inputs `x, y, vx, vy, omega` (journal
//! centre relative to the bushing, its velocity, journal speed) and
//! `oil_temperature` (used only with `use_vogel = true`); outputs `fx, fy,
//! torque, eccentricity_ratio, h_min, attitude_angle, friction_coefficient,
//! power_loss, sommerfeld, asperity_load, film_load, viscosity_used`.
//! `fx, fy` are the forces on the journal; `torque` opposes `omega`.
//!
//! The outputs are algebraic in the inputs, so `do_step` solves nothing and
//! returns `StepOutcome::CompletedOutputsPending`: the film is solved once per
//! step, when the outputs are read with the inputs at the step end (which is
//! where the master's interface coupling asks for the directional derivatives
//! next).
//!
//! Directional derivatives (film stiffness and damping, asked by the master's
//! `[[coupling]]` one direction per call, all at the same inputs):
//!
//! - `fx, fy` along seeds without `oil_temperature`: `J . seed` with the
//!   Jacobian of [`physics::force_jacobian`] (the cavitated set of the solution
//!   frozen: three back-substitutions with the factor of the solve at these
//!   inputs, no new solve), computed once per input point and cached (bit
//!   patterns of the six inputs; a cache of a function of the inputs, not
//!   state: not serialised). The solve at the inputs updates the kept field
//!   (the warm start), which with the active-set solver does not change any result.
//! - Anything else (other outputs, the temperature, PSOR, the concentric or
//!   motionless journal where the Jacobian is undefined): central finite
//!   differences of the physics along the seed, with a step of 1e-4 of the
//!   natural scale of each input (clearance for positions, `c max(|omega|, 1/s)`
//!   and the speed itself for velocities), each side solved from a copy of the
//!   field (the kept field is not touched); exactly with the active-set solver,
//!   to a relative tolerance of 1e-11 with PSOR.
//!
//! Architecture invariant: no physics here, and no `unsafe`.

#![forbid(unsafe_code)]
pub mod physics;
#[cfg(test)]
mod tests;

use fmu_export::{boolean, integer, real, Ctx, ModelSpec, StepOutcome, Store, Unit, UnitError, Vr};
use physics::{BearingOutputs, FdParams, Field, ForceJacobian};
use serde::{Deserialize, Serialize};
use tribology_fmi::journal::ForceJacobianCache;

tribology_fmi::declare_journal_bearing_variables! {
    parameters {
        N_THETA = integer("n_theta").parameter().start_int(72).describe("grid nodes around the circumference");
        N_Z = integer("n_z").parameter().start_int(16).describe("grid intervals over the length (even)");
        TOLERANCE = real("tolerance").parameter().start(1e-6).describe("PSOR only: max change in a sweep / max pressure");
        SOR_OMEGA = real("sor_omega").parameter().start(0.0).describe("over-relaxation factor, 0 = automatic");
        MAX_SWEEPS = integer("max_sweeps").parameter().start_int(20000).describe("sweep limit of one solve");
        USE_PSOR = boolean("use_psor").parameter().start_bool(false).describe("projected SOR instead of the active-set direct solver");
        INLET_AT_MAX_FILM = boolean("inlet_at_max_film").parameter().start_bool(false).describe("hold p = 0 along the line of maximum film (Raimondi-Boyd feed condition); false = fully periodic film");
    }
    outputs {
        P_MAX = real("p_max").output().unit("Pa").describe("maximum film pressure");
        SOLVER_SWEEPS = real("solver_sweeps").output().describe("linear solves of the active-set method (or PSOR sweeps) in the last solve; the warm start makes it small");
    }
}

/// The finite-width bearing unit: its parameters and the warm-start field.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct JournalBearingFdUnit {
    pub params: FdParams,
    pub field: Field,
    /// The force Jacobian at the inputs of the last directional derivative. A cache
    /// of a function of the inputs, not state.
    #[serde(skip)]
    jacobian_cache: ForceJacobianCache,
}

/// Read the parameters from the store (no checks).
pub fn params_from_store(store: &Store) -> Result<FdParams, UnitError> {
    let count = |vr: Vr, name: &str| -> Result<usize, UnitError> {
        let v = store.integer(vr);
        usize::try_from(v).map_err(|_| UnitError::parameter(name, v, "must be positive"))
    };
    Ok(FdParams {
        journal: tribology_fmi::journal::read_params(&JOURNAL, store),
        n_theta: count(N_THETA, "n_theta")?,
        n_z: count(N_Z, "n_z")?,
        tolerance: store.real(TOLERANCE),
        sor_omega: store.real(SOR_OMEGA),
        max_sweeps: count(MAX_SWEEPS, "max_sweeps")?,
        inlet_at_max_film: store.boolean(INLET_AT_MAX_FILM),
        use_psor: store.boolean(USE_PSOR),
    })
}

/// Write the outputs into the store.
pub fn write_outputs(store: &mut Store, o: &BearingOutputs, sweeps: usize) {
    for (vr, v) in output_values(o) {
        store.set_real(vr, v);
    }
    store.set_real(SOLVER_SWEEPS, sweeps as f64);
}

/// All outputs with their value references.
pub fn output_values(o: &BearingOutputs) -> [(Vr, f64); 13] {
    let journal = tribology_fmi::journal::output_values(&JOURNAL, o);
    std::array::from_fn(|i| if i < 12 { journal[i] } else { (P_MAX, o.p_max) })
}

impl JournalBearingFdUnit {
    /// Outputs for the input vector `[x, y, vx, vy, omega, oil_temperature]`,
    /// warm-started from (and updating) `field`, solved to `tolerance`.
    pub fn eval_with(&self, field: &mut Field, tolerance: f64, u: &[f64; 6]) -> (BearingOutputs, physics::SolveStats) {
        let p = FdParams { journal: self.params.at_oil_temperature(u[5]), ..self.params.clone() };
        physics::evaluate_with(&p, field, tolerance, u[0], u[1], u[2], u[3], u[4])
    }

    /// Evaluate at `u` with the kept field, write the outputs, warn if the solve did not converge.
    fn eval_into(&mut self, u: &[f64; 6], store: &mut Store, ctx: &mut Ctx) {
        let mut field = std::mem::take(&mut self.field);
        let (o, stats) = self.eval_with(&mut field, self.params.tolerance, u);
        self.field = field;
        if !stats.converged {
            ctx.warn(format!("Reynolds solve not converged in {} PSOR sweeps (tolerance {}); outputs from the last iterate", stats.sweeps, self.params.tolerance));
        }
        write_outputs(store, &o, stats.sweeps);
    }

    /// [`physics::force_jacobian`] at `u` (viscosity at its oil temperature) with
    /// the kept field, which then holds the solution at `u`.
    pub fn force_jacobian(&mut self, u: &[f64; 6]) -> Option<ForceJacobian> {
        let p = FdParams { journal: self.params.at_oil_temperature(u[5]), ..self.params.clone() };
        physics::force_jacobian(&p, &mut self.field, u[0], u[1], u[2], u[3], u[4])
    }

    fn inputs(store: &Store, dt: f64) -> [f64; 6] {
        INPUTS.map(|vr| store.input_at(vr, dt))
    }
}

impl Unit for JournalBearingFdUnit {
    fn spec() -> ModelSpec {
        let mut spec = ModelSpec::new(
            "journal_bearing_fd",
            env!("CARGO_CRATE_NAME"),
            "Main journal bearing, finite width: 2-D Reynolds equation (finite volumes, Swift-Stieber cavitation by an active-set complementarity solver or projected SOR, warm start) with Greenwood-Tripp asperity contact",
            variables(),
        );
        spec.capabilities.provides_directional_derivative = true;
        spec
    }

    fn new(store: &Store, _ctx: &mut Ctx) -> Result<Self, UnitError> {
        let params = params_from_store(store)?;
        params.validate().map_err(|e| UnitError::parameter(&e.parameter, e.value, &e.reason))?;
        Ok(JournalBearingFdUnit { params, field: Field::default(), jacobian_cache: None })
    }

    fn compute_outputs(&mut self, _time: f64, store: &mut Store, ctx: &mut Ctx) -> Result<(), UnitError> {
        self.eval_into(&Self::inputs(store, 0.0), store, ctx);
        Ok(())
    }

    /// Nothing to advance: the outputs are solved when read, at the inputs then.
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
        let u0 = Self::inputs(store, 0.0);
        let du = fmu_export::seed_on_inputs(&INPUTS, knowns, seed)?;
        let (jac, cache) = tribology_fmi::journal::cached_force_jacobian(self.jacobian_cache, &u0, &du, || self.force_jacobian(&u0));
        self.jacobian_cache = cache;
        if tribology_fmi::journal::needs_finite_difference(jac.as_ref(), unknowns, [FX, FY]) {
            let t = tribology::journal::central_difference_step(&u0, self.params.clearance, &du, 1e-4);
            const TOL_DD: f64 = 1e-11;
            let mut base = self.field.clone();
            self.eval_with(&mut base, TOL_DD, &u0);
            tribology_fmi::journal::central_difference(&u0, &du, t, unknowns, out, |u| {
                let mut field = base.clone();
                output_values(&self.eval_with(&mut field, TOL_DD, u).0)
            })?;
        }
        if let Some(j) = &jac {
            tribology_fmi::journal::apply_force_jacobian(j, &du, unknowns, [FX, FY], out);
        }
        Ok(())
    }
}
