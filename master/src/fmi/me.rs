//! The model-exchange adapter: an in-process model-exchange FMU instance of
//! either FMI version ([`MeModel`]: FMI 2.0 [`super::me2::Model2`], FMI 3.0
//! [`super::me3::Model3`]) under [`MeAdapter`], which serves the one unit
//! interface ([`super::unit::Unit`]) with the same calls as a co-simulation
//! unit (so it runs in a `cosim-host` as well when isolated). The adapter is
//! written once, generic over the model; what differs between the versions is
//! only the calls. Its `do_step(t, h)` integrates the FMU's continuous states
//! from `t` to `t + h` with the unit's solver ([`crate::me`]) and handles the
//! events on the way (FMI 2.0.4 section 3.2.3, FMI 3.0.2 section 3.2.2; the
//! names below are FMI 2.0's, FMI 3.0's counterparts in parentheses):
//!
//! - time events: the solver stops at `nextEventTime` exactly;
//! - state events: a sign change of an event indicator, located by bisection on the
//!   solver's dense output to `EVENT_TOLERANCE` (relative to the time);
//! - step events: `fmi2CompletedIntegratorStep` after every accepted step asks for
//!   event mode (not called when `completedIntegratorStepNotNeeded`, for FMI 3.0
//!   unless `needsCompletedIntegratorStep`);
//! - at an event: `fmi2EnterEventMode`, the event iteration (`fmi2NewDiscreteStates`,
//!   `fmi3UpdateDiscreteStates`, until `newDiscreteStatesNeeded`
//!   (`discreteStatesNeedUpdate`) is false, at most `MAX_EVENT_ITERATIONS`
//!   calls, else the unit fails naming the call), `fmi2EnterContinuousTimeMode`,
//!   states re-read when `valuesOfContinuousStatesChanged`, nominals when
//!   `nominalsOfContinuousStatesChanged`, and the solver restarted;
//! - `terminateSimulation` is the unit's stop request: `do_step` returns
//!   `fmi2Discard` and [`MeUnit::terminated`] answers true, as a
//!   co-simulation FMU's `fmi2Terminated` does.
//!
//! Inputs are continuous over the macro step: the unit declares
//! `canInterpolateInputs`, and the derivatives the master sends
//! (`fmi2SetRealInputDerivatives`) are kept here and give the inputs'
//! polynomial, set at every evaluation of the model.
//!
//! The `bdf` solver is kept from one communication point to the next
//! ([`me::History`]: differences, order, step, Jacobian, LU) and restarts only
//! at events and where an input changed: a unit without inputs is integrated as
//! CVODE in fmpy does it (`CV_NORMAL`: steps past the communication point, the
//! states there from the dense output; without this the BDF restarted at order 1
//! at every point, at 10 to 600 times its tolerance and up to 25 times CVODE's
//! right-hand sides, `book/src/explanation/model-exchange-solver.md`); a unit with inputs lands on each
//! communication point (the inputs there are the master's next values) and goes
//! on with its history across the inputs' jump there (the master's new values
//! against the end of the last step's polynomial: the extrapolation error) when
//! the jump changes the right-hand side by less than the next step's local-error
//! tolerance ([`me::History::keep_across_jump`]), else it restarts. A saved state is the FMU's state plus this wrapper's
//! [`Snapshot`] (states, indicator values, pending time event, stop request,
//! next step size, the solver's history, the inputs' last values): a rollback is
//! exact, bit for bit.
//!
//! Architecture invariant: no `unsafe` (the FMU calls are the [`MeModel`]'s);
//! every failed call is a [`CallError`] naming the unit and the call; never
//! panics on what an FMU returns.

#![deny(unsafe_code)]

use super::import::Fmu;
use super::instance::{CallError, FailStatus, LogMessage, LogSink};
use super::md::ModelExchangeInfo;
use super::me2::Model2;
use super::me3::Model3;
use super::me_model::{at, MeModel};
use super::md::VarRef;
use super::unit::{Site, Unit};
use std::sync::Arc;
use crate::me::{self, Method, Ode, SolveError, Stats, Stop, Tolerances};

/// Event iterations (`fmi2NewDiscreteStates` calls) at one event before the unit fails.
pub const MAX_EVENT_ITERATIONS: usize = 100;
/// Events are located to this times `max(1, |t|)`, s.
pub const EVENT_TOLERANCE: f64 = 1e-12;

/// A unit's solver and tolerances (`[[unit]] solver`, `rtol`, `atol`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MeSettings {
    /// The solver.
    pub method: Method,
    /// Relative tolerance of the local error.
    pub rtol: f64,
    /// Absolute tolerance, times each state's nominal value.
    pub atol: f64,
}

/// The wrapper's state at a communication point: what a rollback restores
/// besides the FMU's own state.
#[derive(Clone, Debug)]
struct Snapshot {
    x: Vec<f64>,
    z: Vec<f64>,
    nominals: Vec<f64>,
    next_time_event: Option<f64>,
    terminated: bool,
    h_hint: f64,
    /// The `bdf` solver kept across communication points.
    history: me::History,
    /// The inputs' values at the end of the last step (the history holds with them).
    u_end: Vec<f64>,
}

/// The wrapper of one model-exchange instance.
pub(super) struct MeUnit {
    info: ModelExchangeInfo,
    settings: MeSettings,
    /// Whether `fmi2GetDirectionalDerivative` gives the Jacobian.
    directional: bool,
    /// Value references of the FMU's Real inputs.
    inputs: Vec<VarRef>,
    /// States, indicator values, nominals, pending time event, stop request, next step.
    now: Snapshot,
    /// This step's input polynomials: value reference, derivatives of order 1 and 2.
    derivatives: Vec<(VarRef, f64, f64)>,
    saved: Vec<Option<Snapshot>>,
    /// The solver's counters over the run.
    pub(super) stats: Stats,
    /// The stop time the FMU was told (`fmi2SetupExperiment`): the solver never
    /// evaluates it after that time.
    pub(super) stop_time: Option<f64>,
}

impl MeUnit {
    /// The wrapper of a fresh instance of an FMU with this interface.
    /// `directional`: whether the Jacobian comes from directional derivatives;
    /// `inputs`: the value references of its Real inputs.
    fn new(info: &ModelExchangeInfo, settings: MeSettings, directional: bool, inputs: Vec<VarRef>) -> MeUnit {
        let n = info.states.len();
        MeUnit {
            info: info.clone(),
            settings,
            directional,
            inputs,
            now: Snapshot {
                x: vec![0.0; n],
                z: vec![0.0; info.event_indicators],
                nominals: vec![1.0; n],
                next_time_event: None,
                terminated: false,
                h_hint: 0.0,
                history: me::History::default(),
                u_end: Vec::new(),
            },
            derivatives: Vec::new(),
            saved: Vec::new(),
            stats: Stats::default(),
            stop_time: None,
        }
    }

    /// Whether the FMU asked to end the simulation (`terminateSimulation`).
    pub(super) fn terminated(&self) -> bool {
        self.now.terminated
    }

    /// Keep this step's input derivatives (`fmi2SetRealInputDerivatives` of the
    /// wrapped unit; orders 1 and 2).
    pub(super) fn set_input_derivatives(&mut self, vrs: &[VarRef], orders: &[i32], values: &[f64]) {
        for ((&vr, &o), &v) in vrs.iter().zip(orders).zip(values) {
            let i = match self.derivatives.iter().position(|d| d.0 == vr) {
                Some(i) => i,
                None => {
                    self.derivatives.push((vr, 0.0, 0.0));
                    self.derivatives.len() - 1
                }
            };
            match o {
                1 => self.derivatives[i].1 = v,
                2 => self.derivatives[i].2 = v,
                _ => {}
            }
        }
    }

    /// After `fmi2ExitInitializationMode` (the FMU is in event mode): the initial
    /// event iteration, `fmi2EnterContinuousTimeMode`, and the states, nominals,
    /// indicators and next time event there.
    fn initialize<M: MeModel>(&mut self, m: &mut M, s: &mut Site, t: f64) -> Result<(), CallError> {
        self.now.history.clear();
        self.event_iteration(m, s, t)?;
        self.continuous(m, s, t, true)
    }

    /// Event iteration at `t` (the FMU in event mode).
    fn event_iteration<M: MeModel>(&mut self, m: &mut M, s: &mut Site, t: f64) -> Result<bool, CallError> {
        let mut changed = false;
        let s = &mut at(s, t);
        for _ in 0..MAX_EVENT_ITERATIONS {
            let info = m.update_discrete_states(s)?;
            changed |= info.values_changed || info.nominals_changed;
            self.now.next_time_event = info.next_event_time;
            if info.terminate {
                self.now.terminated = true;
                return Ok(changed);
            }
            if !info.needs_update {
                return Ok(changed);
            }
        }
        let call = M::UPDATE_DISCRETE_STATES;
        Err(m.error(
            s,
            call,
            FailStatus::Error,
            Some(format!(
                "the event iteration did not converge: newDiscreteStatesNeeded still true after {MAX_EVENT_ITERATIONS} calls of {call} at t = {t} s"
            )),
        ))
    }

    /// `fmi2EnterContinuousTimeMode`, then read the states (when `reread`), the
    /// nominals and the indicators.
    fn continuous<M: MeModel>(&mut self, m: &mut M, s: &mut Site, t: f64, reread: bool) -> Result<(), CallError> {
        if self.now.terminated {
            return Ok(());
        }
        let s = &mut at(s, t);
        m.enter_continuous_time_mode(s)?;
        if reread && !self.now.x.is_empty() {
            m.get_continuous_states(s, &mut self.now.x)?;
            m.get_nominals(s, &mut self.now.nominals)?;
            for v in &mut self.now.nominals {
                if !(v.is_finite() && *v != 0.0) {
                    *v = 1.0;
                }
            }
        }
        if !self.now.z.is_empty() {
            m.get_event_indicators(s, &mut self.now.z)?;
        }
        Ok(())
    }

    /// Integrate from `t` to `t + h` (see the module docs).
    fn do_step<M: MeModel>(&mut self, m: &mut M, s: &mut Site, t: f64, h: f64) -> Result<(), CallError> {
        let t_end = t + h;
        // The inputs' values at t (set by the master just before) start their polynomials.
        let vrs: Vec<VarRef> = self.derivatives.iter().map(|d| d.0).collect();
        let mut u0 = vec![0.0; vrs.len()];
        if !vrs.is_empty() {
            m.unit().get_real(&mut at(s, t), &vrs, &mut u0)?;
        }
        let inputs = Inputs { t0: t, vrs, u0, d: self.derivatives.clone() };
        // The history goes on across the inputs' jump at t (the master's new values
        // against the polynomial's at the end of the step before: an extrapolation
        // error) when the jump is within the solver's tolerance, else it restarts.
        let u_now = self.read_inputs(m, s, t)?;
        if u_now != self.now.u_end && self.now.history.order().is_some() {
            let tol = self.tolerances();
            let (x, mut st) = (self.now.x.clone(), self.stats);
            let mut history = std::mem::take(&mut self.now.history);
            let r = {
                let mut ode = FmuOde { unit: self, model: &mut *m, s: &mut *s, inputs: &inputs, terminate: false };
                history.keep_across_jump(&mut ode, t, &x, &tol, &mut st)
            };
            self.now.history = history;
            self.stats = st;
            r.map_err(|e| self.solve_error(m, s, e))?;
        }
        let mut tc = t;
        let mut events_here = 0;
        let res = me::time_resolution(t_end);
        loop {
            let (stop_at, time_event) = match self.now.next_time_event {
                Some(te) if te <= t_end + res => (te.max(tc), true),
                _ => (t_end, false),
            };
            let mut x = self.now.x.clone();
            let z0 = self.now.z.clone();
            let tol = self.tolerances();
            let (mut hh, mut st, method) = (self.now.h_hint, self.stats, self.settings.method);
            // Past the point only when nothing happens there (no time event, no
            // inputs), and never past the stop time the FMU was told.
            let past = (!time_event && self.inputs.is_empty()).then_some(self.stop_time.unwrap_or(f64::INFINITY));
            let mut history = std::mem::take(&mut self.now.history);
            let (r, terminate) = {
                let mut ode = FmuOde { unit: self, model: &mut *m, s: &mut *s, inputs: &inputs, terminate: false };
                let tol_t = EVENT_TOLERANCE * stop_at.abs().max(1.0);
                let r = me::integrate(&mut ode, method, &tol, tc, stop_at, &mut x, &z0, tol_t, &mut hh, &mut st, &mut history, past);
                (r, ode.terminate)
            };
            self.now.history = history;
            self.now.h_hint = hh;
            self.stats = st;
            let (tr, stop) = r.map_err(|e| self.solve_error(m, s, e))?;
            if terminate {
                self.now.terminated = true;
            }
            if tr <= tc {
                events_here += 1;
                if events_here > MAX_EVENT_ITERATIONS {
                    return Err(m.error(
                        &at(s, tc),
                        M::UPDATE_DISCRETE_STATES,
                        FailStatus::Error,
                        Some(format!("{MAX_EVENT_ITERATIONS} events at t = {tc} s without time advancing (nextEventTime or an event indicator does not move on)")),
                    ));
                }
            } else {
                events_here = 0;
            }
            tc = tr;
            self.now.x = x;
            let event = !matches!(stop, Stop::Reached) || time_event;
            // The FMU at the point reached: time, inputs, states.
            self.set_point(m, s, &inputs, tc)?;
            if self.now.terminated {
                break;
            }
            if event {
                self.now.history.clear();
                m.enter_event_mode(&mut at(s, tc))?;
                let changed = self.event_iteration(m, s, tc)?;
                self.continuous(m, s, tc, changed)?;
                if self.now.terminated {
                    break;
                }
            }
            if tc >= t_end || (time_event && matches!(stop, Stop::Reached) && stop_at >= t_end - res) {
                break;
            }
        }
        self.derivatives.clear();
        self.now.u_end = self.read_inputs(m, s, tc)?;
        if self.now.terminated {
            return Err(m.error(
                &at(s, tc),
                M::UPDATE_DISCRETE_STATES,
                FailStatus::Discard,
                Some(format!("the model-exchange FMU set terminateSimulation at t = {tc} s")),
            ));
        }
        Ok(())
    }

    /// The solver's tolerances now: the unit's settings, the states' nominals as of now
    /// (an event may have changed them).
    fn tolerances(&self) -> Tolerances {
        Tolerances { rtol: self.settings.rtol, atol: self.settings.atol, nominals: self.now.nominals.clone() }
    }

    /// The FMU's Real inputs now (`fmi2GetReal`; none without inputs).
    fn read_inputs<M: MeModel>(&mut self, m: &mut M, s: &mut Site, t: f64) -> Result<Vec<f64>, CallError> {
        let mut u = vec![0.0; self.inputs.len()];
        if !u.is_empty() {
            m.unit().get_real(&mut at(s, t), &self.inputs, &mut u)?;
        }
        Ok(u)
    }

    /// Set time, inputs and states of the FMU to the point `t` (states `self.now.x`).
    fn set_point<M: MeModel>(&mut self, m: &mut M, s: &mut Site, inputs: &Inputs, t: f64) -> Result<(), CallError> {
        let x = self.now.x.clone();
        let mut ode = FmuOde { unit: self, model: m, s, inputs, terminate: false };
        ode.set(t, &x)
    }

    fn solve_error<M: MeModel>(&self, m: &M, site: &mut Site, e: SolveError<CallError>) -> CallError {
        let s = &self.settings;
        match e {
            SolveError::Model(e) => e,
            SolveError::NonFinite { t, state } => m.error(
                &at(site, t),
                M::GET_DERIVATIVES,
                FailStatus::Error,
                Some(format!(
                    "the derivative of state `{}` (or the state itself) is not finite at t = {t} s",
                    self.info.state_names.get(state).map(String::as_str).unwrap_or("?")
                )),
            ),
            SolveError::StepTooSmall { t, h } => m.error(
                &at(site, t),
                M::GET_DERIVATIVES,
                FailStatus::Error,
                Some(format!(
                    "the {} solver's step fell to {h:e} s at t = {t} s without meeting rtol = {:e}, atol = {:e}",
                    s.method.name(),
                    s.rtol,
                    s.atol
                )),
            ),
        }
    }

    /// Save the wrapper's part of the state into `slot` (the FMU's part is saved by the caller).
    pub(super) fn save(&mut self, slot: usize) {
        while self.saved.len() <= slot {
            self.saved.push(None);
        }
        self.saved[slot] = Some(self.now.clone());
    }

    /// Whether the wrapper's part of a state is saved in `slot`.
    fn has_saved(&self, slot: usize) -> bool {
        matches!(self.saved.get(slot), Some(Some(_)))
    }

    /// Restore the wrapper's part of the state saved in `slot`; false if none was saved.
    pub(super) fn restore(&mut self, slot: usize) -> bool {
        let Some(Some(s)) = self.saved.get(slot) else {
            return false;
        };
        self.now.clone_from(s);
        self.derivatives.clear();
        true
    }
}

/// A model-exchange unit: the FMU's model-exchange instance (either FMI
/// version, [`MeModel`]) and the wrapper that integrates it, as one [`Unit`].
/// Values are got and set on the FMU directly; a step is the wrapper's
/// integration; a saved state is the FMU's plus the wrapper's [`Snapshot`],
/// each taken or put back only after the FMU's own call succeeded.
pub(super) struct MeAdapter<M: MeModel> {
    model: M,
    wrapper: MeUnit,
}

/// The model-exchange unit of `fmu` (FMI 2.0 or 3.0, by its description),
/// integrated with `settings`.
pub(super) fn instantiate(fmu: Arc<Fmu>, name: &str, sink: LogSink, settings: MeSettings) -> Result<Box<dyn Unit>, Vec<String>> {
    if fmu.md.is_fmi3() {
        Ok(Box::new(MeAdapter::new(Model3::instantiate(fmu.clone(), name, sink)?, &fmu, settings)?))
    } else {
        Ok(Box::new(MeAdapter::new(Model2::instantiate(fmu.clone(), name, sink)?, &fmu, settings)?))
    }
}

impl<M: MeModel> MeAdapter<M> {
    /// The adapter of the instance `model` of `fmu`, integrated with `settings`.
    fn new(model: M, fmu: &Fmu, settings: MeSettings) -> Result<MeAdapter<M>, Vec<String>> {
        let Some(info) = &fmu.md.model_exchange else {
            return Err(vec!["the FMU has no <ModelExchange> interface".into()]);
        };
        let inputs = fmu.md.variables.iter().filter(|v| v.causality == super::md::Causality::Input && v.var_type == super::md::VarType::Real).map(super::md::Variable::var_ref).collect();
        let wrapper = MeUnit::new(info, settings, model.provides_jacobian(), inputs);
        Ok(MeAdapter { model, wrapper })
    }
}

impl<M: MeModel> Unit for MeAdapter<M> {
    fn setup_experiment(&mut self, s: &mut Site, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<(), CallError> {
        self.wrapper.stop_time = stop;
        self.model.unit().setup_experiment(s, tolerance, start, stop)
    }
    fn enter_initialization_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.model.unit().enter_initialization_mode(s)
    }
    fn exit_initialization_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.model.unit().exit_initialization_mode(s)?;
        let t = s.time;
        self.wrapper.initialize(&mut self.model, s, t)
    }
    fn terminate(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.model.unit().terminate(s)
    }
    fn get_real(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [f64]) -> Result<(), CallError> {
        self.model.unit().get_real(s, vrs, out)
    }
    fn get_integer(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [i32]) -> Result<(), CallError> {
        self.model.unit().get_integer(s, vrs, out)
    }
    fn get_boolean(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [bool]) -> Result<(), CallError> {
        self.model.unit().get_boolean(s, vrs, out)
    }
    fn get_string(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [String]) -> Result<(), CallError> {
        self.model.unit().get_string(s, vrs, out)
    }
    fn set_real(&mut self, s: &mut Site, vrs: &[VarRef], values: &[f64]) -> Result<(), CallError> {
        self.model.unit().set_real(s, vrs, values)
    }
    fn set_integer(&mut self, s: &mut Site, vrs: &[VarRef], values: &[i32]) -> Result<(), CallError> {
        self.model.unit().set_integer(s, vrs, values)
    }
    fn set_boolean(&mut self, s: &mut Site, vrs: &[VarRef], values: &[bool]) -> Result<(), CallError> {
        self.model.unit().set_boolean(s, vrs, values)
    }
    fn set_string(&mut self, s: &mut Site, vrs: &[VarRef], values: &[&str]) -> Result<(), CallError> {
        self.model.unit().set_string(s, vrs, values)
    }
    // The FMI 3.0-only types: forwarded to the instance (an FMI 2.0 one refuses them).
    fn get_int64(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [i64]) -> Result<(), CallError> {
        self.model.unit().get_int64(s, vrs, out)
    }
    fn get_uint64(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [u64]) -> Result<(), CallError> {
        self.model.unit().get_uint64(s, vrs, out)
    }
    fn get_binary(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [Vec<u8>]) -> Result<(), CallError> {
        self.model.unit().get_binary(s, vrs, out)
    }
    fn set_int64(&mut self, s: &mut Site, vrs: &[VarRef], values: &[i64]) -> Result<(), CallError> {
        self.model.unit().set_int64(s, vrs, values)
    }
    fn set_uint64(&mut self, s: &mut Site, vrs: &[VarRef], values: &[u64]) -> Result<(), CallError> {
        self.model.unit().set_uint64(s, vrs, values)
    }
    fn set_binary(&mut self, s: &mut Site, vrs: &[VarRef], values: &[&[u8]]) -> Result<(), CallError> {
        self.model.unit().set_binary(s, vrs, values)
    }
    fn set_real_input_derivatives(&mut self, _s: &mut Site, vrs: &[VarRef], orders: &[i32], values: &[f64]) -> Result<(), CallError> {
        self.wrapper.set_input_derivatives(vrs, orders, values);
        Ok(())
    }
    fn directional_derivative(&mut self, s: &mut Site, unknowns: &[VarRef], knowns: &[VarRef], seed: &[f64], out: &mut [f64]) -> Result<(), CallError> {
        self.model.unit().directional_derivative(s, unknowns, knowns, seed, out)
    }
    fn do_step(&mut self, s: &mut Site, t: f64, h: f64) -> Result<(), CallError> {
        self.wrapper.do_step(&mut self.model, s, t, h)
    }
    fn terminated(&mut self, _s: &mut Site) -> bool {
        self.wrapper.terminated()
    }
    fn save_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError> {
        self.model.get_fmu_state(s, slot)?;
        self.wrapper.save(slot);
        Ok(())
    }
    fn restore_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError> {
        if !self.wrapper.has_saved(slot) {
            return Err(self.model.error(s, M::NO_STATE_SAVED, FailStatus::Error, Some(format!("no state is saved in slot {slot}"))));
        }
        // The wrapper's snapshot only once the FMU is back at that state too.
        self.model.set_fmu_state(s, slot)?;
        self.wrapper.restore(slot);
        Ok(())
    }
    fn free_states(&mut self) {
        self.model.free_fmu_states();
    }
    fn can_roll_back(&self) -> bool {
        self.model.can_roll_back()
    }
    fn take_recent(&self) -> Vec<LogMessage> {
        self.model.unit_ref().take_recent()
    }
    fn me_stats(&self) -> Option<Stats> {
        Some(self.wrapper.stats)
    }
}

/// The inputs' polynomials over one macro step.
struct Inputs {
    t0: f64,
    vrs: Vec<VarRef>,
    u0: Vec<f64>,
    d: Vec<(VarRef, f64, f64)>,
}

/// The FMU as the solver sees it, at one macro step.
struct FmuOde<'a, 'b, M: MeModel> {
    unit: &'a mut MeUnit,
    model: &'a mut M,
    s: &'a mut Site<'b>,
    inputs: &'a Inputs,
    /// `fmi2CompletedIntegratorStep` set `terminateSimulation`.
    terminate: bool,
}

impl<M: MeModel> FmuOde<'_, '_, M> {
    /// `fmi2SetTime(t)`, the inputs at `t`, `fmi2SetContinuousStates(x)`.
    fn set(&mut self, t: f64, x: &[f64]) -> Result<(), CallError> {
        let s = &mut at(self.s, t);
        self.model.set_time(s)?;
        let inp = self.inputs;
        if !inp.vrs.is_empty() {
            let dt = t - inp.t0;
            let u: Vec<f64> = inp.d.iter().zip(&inp.u0).map(|(d, u0)| u0 + dt * (d.1 + 0.5 * dt * d.2)).collect();
            self.model.unit().set_real(s, &inp.vrs, &u)?;
        }
        if !x.is_empty() {
            self.model.set_continuous_states(s, x)?;
        }
        Ok(())
    }
}

impl<M: MeModel> Ode for FmuOde<'_, '_, M> {
    type Error = CallError;

    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), CallError> {
        self.set(t, x)?;
        if dx.is_empty() {
            return Ok(());
        }
        self.model.get_derivatives(&mut at(self.s, t), dx)
    }

    fn jacobian(&mut self, t: f64, x: &[f64], jac: &mut [f64]) -> Result<bool, CallError> {
        if !self.unit.directional {
            return Ok(false);
        }
        self.set(t, x)?;
        let n = x.len();
        let s = &mut at(self.s, t);
        let info = &self.unit.info;
        for c in 0..n {
            let known = [info.states[c]];
            let seed = [1.0];
            let col = &mut jac[c * n..(c + 1) * n];
            self.model.unit().directional_derivative(s, &info.derivatives, &known, &seed, col)?;
        }
        Ok(true)
    }

    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), CallError> {
        self.set(t, x)?;
        if z.is_empty() {
            return Ok(());
        }
        self.model.get_event_indicators(&mut at(self.s, t), z)
    }

    fn completed_step(&mut self, t: f64, x: &[f64]) -> Result<bool, CallError> {
        if self.unit.info.caps.completed_integrator_step_not_needed {
            return Ok(false);
        }
        self.set(t, x)?;
        let r = self.model.completed_integrator_step(&mut at(self.s, t))?;
        if r.terminate {
            self.terminate = true;
            return Ok(true);
        }
        Ok(r.enter_event_mode)
    }
}
