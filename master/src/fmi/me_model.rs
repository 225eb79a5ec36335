//! What the model-exchange adapter ([`super::me`]) needs of a model-exchange
//! FMU, whatever its FMI version: [`MeModel`], implemented by the FMI 2.0
//! instance ([`super::me2::Model2`], a `Local2` created as `fmi2ModelExchange`)
//! and the FMI 3.0 one ([`super::me3::Model3`], a `Local3` created by
//! `fmi3InstantiateModelExchange`). The adapter and its solver loop are
//! written once, over this trait; each implementation is only the calls.
//!
//! The trait is generic (the adapter is `MeAdapter<M: MeModel>`), not
//! object-safe: the adapter is chosen once per unit, and the calls here are
//! on the path of every right-hand side (several per solver step), so they
//! are static calls; the call names are associated constants, so that the
//! adapter's own messages name the version's function. The adapter itself is
//! a [`Unit`] and so boxed as any unit is.
//!
//! The typed get/set, initialization, termination, directional derivatives
//! and the FMU state are the instance's own [`Unit`] calls ([`MeModel::unit`]),
//! so they are written once per version, for co-simulation and model exchange
//! alike.
//!
//! Architecture invariant: declarations only; no FMU call and no `unsafe` here.

#![deny(unsafe_code)]

use super::instance::{CallError, FailStatus};
use super::unit::{Site, Unit};

/// What one step of the event iteration said (`fmi2NewDiscreteStates`'
/// `fmi2EventInfo`, `fmi3UpdateDiscreteStates`' out arguments).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct DiscreteStates {
    /// `newDiscreteStatesNeeded` / `discreteStatesNeedUpdate`: iterate again.
    pub needs_update: bool,
    /// `terminateSimulation`.
    pub terminate: bool,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominals_changed: bool,
    /// `valuesOfContinuousStatesChanged`.
    pub values_changed: bool,
    /// `nextEventTime`, when `nextEventTimeDefined`.
    pub next_event_time: Option<f64>,
}

/// What `fmi2CompletedIntegratorStep` / `fmi3CompletedIntegratorStep` said.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct StepCompleted {
    /// `enterEventMode`: a step event.
    pub enter_event_mode: bool,
    /// `terminateSimulation`.
    pub terminate: bool,
}

/// A model-exchange FMU instance, as the adapter calls it. Every call is
/// counted in `s` under its FMI name and fails with a [`CallError`] at
/// `s.time`; vectors have the lengths the description gives (the number of
/// states, of event indicators).
pub(super) trait MeModel: Send {
    /// The event-iteration call (`fmi2NewDiscreteStates`, `fmi3UpdateDiscreteStates`).
    const UPDATE_DISCRETE_STATES: &'static str;
    /// The right-hand side (`fmi2GetDerivatives`, `fmi3GetContinuousStateDerivatives`).
    const GET_DERIVATIVES: &'static str;
    /// Restoring a state (`fmi2SetFMUstate`, `fmi3SetFMUState`), with no state saved.
    const NO_STATE_SAVED: &'static str;

    /// The instance as a unit: initialization, termination, typed get/set,
    /// directional derivatives, FMU state (get, set, free), log messages.
    fn unit(&mut self) -> &mut dyn Unit;
    /// As [`MeModel::unit`], read-only.
    fn unit_ref(&self) -> &dyn Unit;
    /// Whether the model-exchange interface can save and restore its state
    /// (declared in `<ModelExchange>` and exported).
    fn can_roll_back(&self) -> bool;
    /// Whether the solver may take its Jacobian from directional derivatives
    /// of the derivatives with respect to the states.
    fn provides_jacobian(&self) -> bool;

    /// `fmi2SetTime` / `fmi3SetTime` to `s.time`.
    fn set_time(&mut self, s: &mut Site) -> Result<(), CallError>;
    /// `fmi2SetContinuousStates` / `fmi3SetContinuousStates`.
    fn set_continuous_states(&mut self, s: &mut Site, x: &[f64]) -> Result<(), CallError>;
    /// `fmi2GetContinuousStates` / `fmi3GetContinuousStates`.
    fn get_continuous_states(&mut self, s: &mut Site, x: &mut [f64]) -> Result<(), CallError>;
    /// `fmi2GetDerivatives` / `fmi3GetContinuousStateDerivatives`.
    fn get_derivatives(&mut self, s: &mut Site, dx: &mut [f64]) -> Result<(), CallError>;
    /// `fmi2GetEventIndicators` / `fmi3GetEventIndicators`.
    fn get_event_indicators(&mut self, s: &mut Site, z: &mut [f64]) -> Result<(), CallError>;
    /// `fmi2GetNominalsOfContinuousStates` / `fmi3GetNominalsOfContinuousStates`.
    fn get_nominals(&mut self, s: &mut Site, nominals: &mut [f64]) -> Result<(), CallError>;
    /// `fmi2EnterEventMode` / `fmi3EnterEventMode`.
    fn enter_event_mode(&mut self, s: &mut Site) -> Result<(), CallError>;
    /// One step of the event iteration (`fmi2NewDiscreteStates` / `fmi3UpdateDiscreteStates`).
    fn update_discrete_states(&mut self, s: &mut Site) -> Result<DiscreteStates, CallError>;
    /// `fmi2EnterContinuousTimeMode` / `fmi3EnterContinuousTimeMode`.
    fn enter_continuous_time_mode(&mut self, s: &mut Site) -> Result<(), CallError>;
    /// `fmi2CompletedIntegratorStep` / `fmi3CompletedIntegratorStep` with
    /// `noSetFMUStatePriorToCurrentPoint = false` (the master may roll back).
    fn completed_integrator_step(&mut self, s: &mut Site) -> Result<StepCompleted, CallError>;

    /// Save the FMU's state into `slot` (`fmi2GetFMUstate` / `fmi3GetFMUState`).
    fn get_fmu_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError> {
        self.unit().save_state(s, slot)
    }
    /// Put the FMU back at the state in `slot` (`fmi2SetFMUstate` / `fmi3SetFMUState`).
    fn set_fmu_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError> {
        self.unit().restore_state(s, slot)
    }
    /// Free the saved states (`fmi2FreeFMUstate` / `fmi3FreeFMUState`).
    fn free_fmu_states(&mut self) {
        self.unit().free_states()
    }

    /// A failure the adapter finds itself (not an FMU status) at `s.time`,
    /// named after `call`, with what the FMU logged and `why`.
    fn error(&self, s: &Site, call: &'static str, status: FailStatus, why: Option<String>) -> CallError {
        let mut messages: Vec<String> = self.unit_ref().take_recent().into_iter().map(|m| m.message).collect();
        messages.extend(why);
        CallError { instance: s.name.to_string(), call, status, time: s.time, messages }
    }
}

/// `s` at the time `t`: the calls made for a point inside a step are counted
/// with the step's and fail naming their own time.
pub(super) fn at<'s>(s: &'s mut Site<'_>, t: f64) -> Site<'s> {
    Site { name: s.name, time: t, stats: &mut *s.stats }
}
