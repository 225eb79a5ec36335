//! The FMI 3.0 [`MeModel`]: an FMI 3.0 instance created by
//! `fmi3InstantiateModelExchange` ([`Local3`], whose own [`Unit`] calls give
//! the typed get/set, `fmi3EnterInitializationMode` with the experiment,
//! directional derivatives and FMU state) and the model-exchange functions
//! bound for it ([`Fmi3MeFunctions`], FMI 3.0.2 section 3.2).
//!
//! FMI 3.0's `fmi3Boolean` out-arguments are read back as bytes (nonzero =
//! true), as `local3` does, so an FMU writing another value than 0 or 1 cannot
//! make an invalid `bool`. The numbers of states and event indicators the
//! description gives are checked against `fmi3GetNumberOfContinuousStates` /
//! `fmi3GetNumberOfEventIndicators` once, after instantiation: the vectors the
//! adapter passes have those lengths.
//!
//! Architecture invariant: `unsafe` only in the FFI calls, each with a
//! `// SAFETY:` comment; every status checked by [`checked`] under its
//! `fmi3*` name; never panics on what an FMU returns.

use super::import::{Fmi3MeFunctions, Fmu};
use super::instance::{checked, CallError, LogSink};
use super::local3::Local3;
use super::me_model::{DiscreteStates, MeModel, StepCompleted};
use super::unit::{Site, Unit};
use fmi_sys::fmi3::{self, fmi3Instance, fmi3Status};
use std::sync::Arc;

/// An FMI 3.0 model-exchange instance.
pub(super) struct Model3 {
    fmu: Local3,
    fns: Fmi3MeFunctions,
    /// Directional derivatives serve as the Jacobian (declared and exported;
    /// array states too: `Local3` asks the FMU for whole arrays).
    jacobian: bool,
    /// For `fmi3GetFMUState` and friends: whether `<ModelExchange>` declares them and they are exported.
    roll_back: bool,
}

/// A C `bool` out-argument read as a byte.
fn out(b: &mut u8) -> *mut bool {
    b as *mut u8 as *mut bool
}

impl Model3 {
    /// `fmi3InstantiateModelExchange` of `fmu`; the numbers of states and
    /// event indicators it reports must be those of its description.
    pub(super) fn instantiate(fmu: Arc<Fmu>, name: &str, sink: LogSink) -> Result<Model3, Vec<String>> {
        let (Some(fns), Some(info)) = (fmu.fns3().and_then(|f| f.me), fmu.md.model_exchange.as_ref()) else {
            return Err(vec!["the FMI 3.0 model-exchange functions are not bound".into()]);
        };
        let jacobian = fmu.me_provides_directional_derivative();
        let roll_back = fmu.me_can_roll_back();
        let (nx, nz) = (info.states.len(), info.event_indicators);
        let local = Local3::instantiate(&fmu, name, sink, true)?;
        let m = Model3 { fmu: local, fns, jacobian, roll_back };
        for (what, f, declared) in [
            ("fmi3GetNumberOfContinuousStates", fns.get_number_of_continuous_states, nx),
            ("fmi3GetNumberOfEventIndicators", fns.get_number_of_event_indicators, nz),
        ] {
            let mut n = 0usize;
            // SAFETY: live instance; `n` is a valid out-pointer.
            let st = unsafe { f(m.fmu.inst, &mut n) };
            if st > fmi3::FMI3_WARNING {
                let mut msgs: Vec<String> = m.fmu.env.sink.take_recent().into_iter().map(|l| l.message).collect();
                msgs.insert(0, format!("{what} returned status {st}"));
                return Err(msgs);
            }
            if n != declared {
                return Err(vec![format!("{what} says {n}, the model description {declared} (<ContinuousStateDerivative> / <EventIndicator> elements)")]);
            }
        }
        m.fmu.env.sink.take_recent();
        Ok(m)
    }

    /// Make one call `f` on the instance, timed and checked under `call`.
    fn call(&mut self, s: &mut Site, call: &'static str, f: impl FnOnce(fmi3Instance) -> fmi3Status) -> Result<(), CallError> {
        let t = s.stats.clock();
        let st = f(self.fmu.inst);
        checked(s, call, st, t, &self.fmu.env.sink)
    }

    /// A `fmi3Get*` of a vector of Float64 (derivatives, indicators, states, nominals) into `out`.
    fn vector(&mut self, s: &mut Site, call: &'static str, f: fmi3::GetRealVector, out: &mut [f64]) -> Result<(), CallError> {
        // SAFETY: live instance; `out` has the length the FMU reported (the
        // number of states, or of event indicators, checked at instantiation).
        self.call(s, call, |i| unsafe { f(i, out.as_mut_ptr(), out.len()) })
    }
}

impl MeModel for Model3 {
    const UPDATE_DISCRETE_STATES: &'static str = "fmi3UpdateDiscreteStates";
    const GET_DERIVATIVES: &'static str = "fmi3GetContinuousStateDerivatives";
    const NO_STATE_SAVED: &'static str = "fmi3SetFMUState (no state saved)";

    fn unit(&mut self) -> &mut dyn Unit {
        &mut self.fmu
    }
    fn unit_ref(&self) -> &dyn Unit {
        &self.fmu
    }
    fn can_roll_back(&self) -> bool {
        self.roll_back
    }
    fn provides_jacobian(&self) -> bool {
        self.jacobian
    }
    fn set_time(&mut self, s: &mut Site) -> Result<(), CallError> {
        let (f, t) = (self.fns.set_time, s.time);
        // SAFETY: live instance in continuous-time or event mode.
        self.call(s, "fmi3SetTime", |i| unsafe { f(i, t) })
    }
    fn set_continuous_states(&mut self, s: &mut Site, x: &[f64]) -> Result<(), CallError> {
        let f = self.fns.set_continuous_states;
        // SAFETY: live instance; `x` has the number of states.
        self.call(s, "fmi3SetContinuousStates", |i| unsafe { f(i, x.as_ptr(), x.len()) })
    }
    fn get_continuous_states(&mut self, s: &mut Site, x: &mut [f64]) -> Result<(), CallError> {
        self.vector(s, "fmi3GetContinuousStates", self.fns.get_continuous_states, x)
    }
    fn get_derivatives(&mut self, s: &mut Site, dx: &mut [f64]) -> Result<(), CallError> {
        self.vector(s, "fmi3GetContinuousStateDerivatives", self.fns.get_continuous_state_derivatives, dx)
    }
    fn get_event_indicators(&mut self, s: &mut Site, z: &mut [f64]) -> Result<(), CallError> {
        self.vector(s, "fmi3GetEventIndicators", self.fns.get_event_indicators, z)
    }
    fn get_nominals(&mut self, s: &mut Site, nominals: &mut [f64]) -> Result<(), CallError> {
        self.vector(s, "fmi3GetNominalsOfContinuousStates", self.fns.get_nominals_of_continuous_states, nominals)
    }
    fn enter_event_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        let f = self.fns.enter_event_mode;
        // SAFETY: live instance in continuous-time mode.
        self.call(s, "fmi3EnterEventMode", |i| unsafe { f(i) })
    }
    fn update_discrete_states(&mut self, s: &mut Site) -> Result<DiscreteStates, CallError> {
        let f = self.fns.update_discrete_states;
        self.fmu.update_discrete_states(s, f)
    }
    fn enter_continuous_time_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        let f = self.fns.enter_continuous_time_mode;
        // SAFETY: live instance in event mode.
        self.call(s, "fmi3EnterContinuousTimeMode", |i| unsafe { f(i) })
    }
    fn completed_integrator_step(&mut self, s: &mut Site) -> Result<StepCompleted, CallError> {
        let f = self.fns.completed_integrator_step;
        let (mut enter, mut term) = (0u8, 0u8);
        // noSetFMUStatePriorToCurrentPoint = false: the master may roll back.
        // SAFETY: live instance in continuous-time mode; both out-pointers point to one-byte locals.
        self.call(s, "fmi3CompletedIntegratorStep", |i| unsafe { f(i, false, out(&mut enter), out(&mut term)) })?;
        Ok(StepCompleted { enter_event_mode: enter != 0, terminate: term != 0 })
    }
}
