//! The FMI 2.0 [`MeModel`]: an FMI 2.0 instance created as
//! `fmi2ModelExchange` ([`Local2`], whose own [`Unit`] calls give the typed
//! get/set, initialization, directional derivatives and FMU state) and the
//! model-exchange functions bound for it ([`Fmi2MeFunctions`], FMI 2.0.4
//! section 3.2).
//!
//! Architecture invariant: `unsafe` only in the FFI calls, each with a
//! `// SAFETY:` comment; every status checked by [`checked`] under its
//! `fmi2*` name; never panics on what an FMU returns.

use super::ffi;
use super::import::{Fmi2MeFunctions, Fmu};
use super::instance::{checked, CallError, LogSink};
use super::local2::Local2;
use super::me_model::{DiscreteStates, MeModel, StepCompleted};
use super::unit::{Site, Unit};
use std::sync::Arc;

/// An FMI 2.0 model-exchange instance.
pub(super) struct Model2 {
    fmu: Local2,
    fns: Fmi2MeFunctions,
}

impl Model2 {
    /// `fmi2Instantiate` of `fmu` as `fmi2ModelExchange`.
    pub(super) fn instantiate(fmu: Arc<Fmu>, name: &str, sink: LogSink) -> Result<Model2, Vec<String>> {
        let Some(fns) = fmu.fns2().and_then(|f| f.me) else {
            return Err(vec!["the model-exchange functions are not bound".into()]);
        };
        let fmu = Local2::instantiate(fmu, name, sink, ffi::FMI2_MODEL_EXCHANGE)?;
        Ok(Model2 { fmu, fns })
    }

    /// Make one call `f` on the component, timed and checked under `call`.
    fn call(&mut self, s: &mut Site, call: &'static str, f: impl FnOnce(ffi::fmi2Component) -> ffi::fmi2Status) -> Result<(), CallError> {
        let t = s.stats.clock();
        let st = f(self.fmu.comp);
        checked(s, call, st, t, &self.fmu.sink)
    }

    /// A `fmi2Get*` of a vector of Reals (derivatives, indicators, states, nominals) into `out`.
    fn vector(&mut self, s: &mut Site, call: &'static str, f: ffi::GetRealVector, out: &mut [f64]) -> Result<(), CallError> {
        // SAFETY: live component; `out` has the length the FMU expects (the
        // number of states, or `numberOfEventIndicators`).
        self.call(s, call, |c| unsafe { f(c, out.as_mut_ptr(), out.len()) })
    }
}

impl MeModel for Model2 {
    const UPDATE_DISCRETE_STATES: &'static str = "fmi2NewDiscreteStates";
    const GET_DERIVATIVES: &'static str = "fmi2GetDerivatives";
    const NO_STATE_SAVED: &'static str = "fmi2SetFMUstate (no state saved)";

    fn unit(&mut self) -> &mut dyn Unit {
        &mut self.fmu
    }
    fn unit_ref(&self) -> &dyn Unit {
        &self.fmu
    }
    fn can_roll_back(&self) -> bool {
        self.fmu.me_can_roll_back()
    }
    fn provides_jacobian(&self) -> bool {
        self.fmu.fmu().me_provides_directional_derivative()
    }
    fn set_time(&mut self, s: &mut Site) -> Result<(), CallError> {
        let (f, t) = (self.fns.set_time, s.time);
        // SAFETY: live component in continuous-time or event mode.
        self.call(s, "fmi2SetTime", |c| unsafe { f(c, t) })
    }
    fn set_continuous_states(&mut self, s: &mut Site, x: &[f64]) -> Result<(), CallError> {
        let f = self.fns.set_continuous_states;
        // SAFETY: live component; `x` has the number of states.
        self.call(s, "fmi2SetContinuousStates", |c| unsafe { f(c, x.as_ptr(), x.len()) })
    }
    fn get_continuous_states(&mut self, s: &mut Site, x: &mut [f64]) -> Result<(), CallError> {
        self.vector(s, "fmi2GetContinuousStates", self.fns.get_continuous_states, x)
    }
    fn get_derivatives(&mut self, s: &mut Site, dx: &mut [f64]) -> Result<(), CallError> {
        self.vector(s, "fmi2GetDerivatives", self.fns.get_derivatives, dx)
    }
    fn get_event_indicators(&mut self, s: &mut Site, z: &mut [f64]) -> Result<(), CallError> {
        self.vector(s, "fmi2GetEventIndicators", self.fns.get_event_indicators, z)
    }
    fn get_nominals(&mut self, s: &mut Site, nominals: &mut [f64]) -> Result<(), CallError> {
        self.vector(s, "fmi2GetNominalsOfContinuousStates", self.fns.get_nominals_of_continuous_states, nominals)
    }
    fn enter_event_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        let f = self.fns.enter_event_mode;
        // SAFETY: live component in continuous-time mode.
        self.call(s, "fmi2EnterEventMode", |c| unsafe { f(c) })
    }
    fn update_discrete_states(&mut self, s: &mut Site) -> Result<DiscreteStates, CallError> {
        let f = self.fns.new_discrete_states;
        let mut info = ffi::fmi2EventInfo::default();
        // SAFETY: live component in event mode; `info` is a valid out-pointer of the C layout.
        self.call(s, "fmi2NewDiscreteStates", |c| unsafe { f(c, &mut info) })?;
        let b = |x: ffi::fmi2Boolean| x != ffi::FMI2_FALSE;
        Ok(DiscreteStates {
            needs_update: b(info.new_discrete_states_needed),
            terminate: b(info.terminate_simulation),
            nominals_changed: b(info.nominals_of_continuous_states_changed),
            values_changed: b(info.values_of_continuous_states_changed),
            next_event_time: b(info.next_event_time_defined).then_some(info.next_event_time),
        })
    }
    fn enter_continuous_time_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        let f = self.fns.enter_continuous_time_mode;
        // SAFETY: live component in event mode.
        self.call(s, "fmi2EnterContinuousTimeMode", |c| unsafe { f(c) })
    }
    fn completed_integrator_step(&mut self, s: &mut Site) -> Result<StepCompleted, CallError> {
        let f = self.fns.completed_integrator_step;
        let (mut enter, mut term) = (ffi::FMI2_FALSE, ffi::FMI2_FALSE);
        // noSetFMUStatePriorToCurrentPoint = false: the master may roll back.
        // SAFETY: live component; both out-pointers are valid.
        self.call(s, "fmi2CompletedIntegratorStep", |c| unsafe { f(c, ffi::FMI2_FALSE, &mut enter, &mut term) })?;
        Ok(StepCompleted { enter_event_mode: enter != ffi::FMI2_FALSE, terminate: term != ffi::FMI2_FALSE })
    }
}
