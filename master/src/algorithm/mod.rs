//! The master algorithm: it carries out the plan of a [`crate::system::System`]
//! (unit order, loops, per-connection tolerances, coupled forces), one idea per
//! submodule (listed in master/ARCHITECTURE.md); [`Master`] holds the instances
//! and the values kept between communication points, [`Execution`] the loop.
//!
//! # Call order (FMI 2.0 co-simulation)
//! 1. per unit: `fmi2Instantiate`, `fmi2SetupExperiment`, the scenario's
//!    settings (`fmi2Set*`), `fmi2EnterInitializationMode`;
//! 2. [`Master::propagate`]: outputs and inputs in the order of direct
//!    feedthrough, algebraic loops as a fixed point until no value changes by
//!    more than `init_tolerance * (1 + |y|)` (else a failure after
//!    `init_max_iterations`); `fmi2ExitInitializationMode`; propagate again;
//! 3. each macro step `t -> t + h`: save every state (`fmi2GetFMUstate`, error
//!    control only); the interface-Jacobian hook; input polynomials;
//!    `fmi2DoStep` (Jacobi: all units on the values at `t`, serially or on
//!    the worker pool with identical results, [`parallel`]; Gauss-Seidel: in order, later units see
//!    earlier outputs at `t + h` as a linear interpolant); propagate at
//!    `t + h`; estimate the error; accept, or roll back (`fmi2SetFMUstate`)
//!    and retry.
//!
//! The first `p` steps (history too short for order `p`) extrapolate at the
//! order the history allows and are error-tested at that order
//! ([`controller`], "The start"). If any unit cannot save its state, error
//! control is off (with a warning) and the run uses the fixed `step`. A unit
//! asking to stop (`fmi2Discard` with `fmi2Terminated`) ends the run
//! successfully after that step.
//!
//! An FMI 3.0 unit with `early_return` that stops at `t_e < t + h` makes
//! `t_e` a communication point of the whole system: every unit is rolled
//! back and the step retried to end exactly at `t_e` (when every unit
//! stopped there, as a unit alone does, the attempt is kept instead);
//! fixed steps then go on to the grid point the attempt aimed at. So a
//! system with such a unit and more than one unit saves every state before
//! each step, also with fixed steps, and needs every unit able to
//! ([`rollback`]).
//!
//! Architecture invariant: this module never writes files; observers get read-only views.

pub mod controller;
mod error;
pub mod execution;
mod extrapolation;
pub mod failure;
mod jacobian;
mod parallel;
mod propagation;
mod rollback;
mod step;
mod values;
pub use values::Exact;

pub use controller::{Controller, StepMode};
pub use execution::{Execution, Outcome, Rejection, Status, StepOutcome, Stopped};
pub use failure::Failure;

use crate::fmi::{CallError, FailStatus, Instance};
use crate::scenario::Stop;
use crate::system::{System, Value};
use extrapolation::History;

/// Per-unit scratch buffers for setting inputs.
#[derive(Default, Clone)]
struct Scratch {
    vrs: Vec<crate::fmi::VarRef>,
    values: Vec<f64>,
    /// Polynomial per input: (c1, c2) and the predicted value at the step end.
    c1: Vec<f64>,
    c2: Vec<f64>,
    pred_end: Vec<f64>,
    der_vrs: Vec<crate::fmi::VarRef>,
    der_orders: Vec<i32>,
    der_values: Vec<f64>,
    old: Vec<f64>,
    /// Steps (accepted, rejected) in which this input had the largest weighted defect.
    limiting: Vec<[u64; 2]>,
    /// Steps accepted as carrying a jump of this input (`on_jump = "restart"`).
    jumps: Vec<u64>,
}

/// A running co-simulation: the instances and the values the algorithm keeps
/// between communication points.
pub struct Master<'s> {
    pub(crate) sys: &'s System,
    pub(crate) inst: Vec<Instance>,
    out: Vec<Vec<f64>>,
    /// The outputs' values an `f64` does not carry (Strings, 64-bit
    /// integers, bytes), by output index ([`values`]).
    exact: Vec<values::Exact>,
    /// `exact` at the last accepted point.
    accepted_exact: Vec<values::Exact>,
    typed: Vec<values::TypedScratch>,
    hist: History,
    scratch: Vec<Scratch>,
    mode: StepMode,
    save_states: bool,
    pub(crate) time: f64,
    warnings: Vec<String>,
    initialized: bool,
    forced_steps: u64,
    /// Steps accepted as carrying a jump of a coupling signal.
    jumps: u64,
    /// Per `[[coupling]]`: Jacobian and buffers.
    cpl: Vec<crate::coupling::CouplingState>,
    /// How adaptive settling ended, and the name of the signal it reports.
    settled: Option<(crate::settling::SettleReport, String)>,
    /// Asked before every macro step: a signal ends the run there.
    pub interrupt: Option<crate::interrupt::Interrupt>,
    /// The worker pool of `threads > 1` ([`parallel`]), made once per run.
    workers: Option<parallel::Workers>,
    /// Per unit: its place in the propagation order (`usize::MAX`: not in it).
    propagation_position: Vec<usize>,
    /// Per unit and input: the partials of a coupled force ([`jacobian::force_terms`]).
    force_terms: Vec<Vec<Vec<jacobian::ForceTerm>>>,
    /// The coupling partials per motion unit, set in one call ([`jacobian::partial_batches`]).
    partial_batches: Vec<jacobian::PartialBatch>,
    /// Per unit: which outputs are read at every point, which only at recorded ones ([`values::ReadPlan`]).
    reads: Vec<values::ReadPlan>,
    /// Every output read at the current point (during initialization, once
    /// recording, and for the whole run when an observer asks for it,
    /// [`crate::observer::Observer::reads_every_output`]).
    pub(crate) read_all: bool,
    /// `read_all` outside initialization.
    pub(crate) always_read_all: bool,
    /// Whether the deferred outputs were read at the current point ([`Master::read_recorded`]).
    pub(crate) recorded_fresh: bool,
    /// The outputs inputs and couplings extrapolate, each once ([`Master::fill_polys`]).
    poly_sources: Vec<(usize, usize)>,
    /// Their polynomials `(c1, c2)` at the current attempt, shaped like `out`.
    polys: Vec<Vec<(f64, f64)>>,
    /// An attempt's buffer: which units have stepped (Gauss-Seidel; [`step`]).
    stepped: Vec<bool>,
    /// An attempt's buffer: the couplings' Jacobians evaluated ([`jacobian`]).
    evaluated: Vec<Option<Result<(), Failure>>>,
}

impl<'s> Master<'s> {
    /// Instantiate every unit and apply the settings (before initialization).
    pub fn new(sys: &'s System, mode: StepMode, echo_log: bool) -> Result<Master<'s>, Failure> {
        Master::with_host(sys, mode, echo_log, None)
    }

    /// As [`Master::new`], with isolated units in the host executable `host`
    /// (`None`: the default lookup, [`crate::fmi::remote::host_executable`]).
    pub fn with_host(sys: &'s System, mode: StepMode, echo_log: bool, host: Option<&std::path::Path>) -> Result<Master<'s>, Failure> {
        rollback::check_early_return(sys)?;
        let mut inst = Vec::new();
        for (p, decl) in sys.units.iter().zip(&sys.scenario.units) {
            let i = Instance::for_unit_with(p, decl.step_options, echo_log, host).map_err(|e| {
                Failure::Call(CallError {
                    instance: p.name.clone(),
                    call: "fmi2Instantiate",
                    status: FailStatus::Error,
                    time: sys.scenario.start_time,
                    messages: vec![e.to_string()],
                })
            })?;
            inst.push(i);
        }
        let out: Vec<Vec<f64>> = sys
            .units
            .iter()
            .map(|p| vec![0.0; p.outputs.len()])
            .collect();
        let hist = History::new(&out);
        let exact: Vec<values::Exact> = sys.units.iter().map(values::Exact::for_unit).collect();
        let scratch = sys
            .units
            .iter()
            .map(|p| {
                let m = p.inputs.len();
                Scratch {
                    vrs: p.inputs.iter().map(|i| i.vr).collect(),
                    values: vec![0.0; m],
                    c1: vec![0.0; m],
                    c2: vec![0.0; m],
                    pred_end: vec![0.0; m],
                    der_vrs: Vec::with_capacity(2 * m),
                    der_orders: Vec::with_capacity(2 * m),
                    der_values: Vec::with_capacity(2 * m),
                    old: vec![0.0; p.outputs.len()],
                    limiting: vec![[0; 2]; m],
                    jumps: vec![0; m],
                }
            })
            .collect();
        let mode = rollback::effective_mode(sys, mode);
        let save_states = matches!(mode, StepMode::Controlled(_)) || rollback::early_return_needs_rollback(sys);
        let cpl = sys
            .couplings
            .iter()
            .map(crate::coupling::CouplingState::new)
            .collect();
        let mut warnings = sys.warnings.clone();
        let threads = sys.scenario.algorithm.threads.min(sys.units.len());
        let workers = if threads > 1 {
            match parallel::Workers::new(threads, sys.units.len()) {
                Ok(w) => Some(w),
                Err(why) => {
                    warnings.push(format!("threads = {threads}: {why}; the units run on one thread"));
                    None
                }
            }
        } else {
            None
        };
        let mut propagation_position = vec![usize::MAX; sys.units.len()];
        for (k, &u) in sys.ordering.propagation.iter().enumerate() {
            propagation_position[u] = k;
        }
        Ok(Master {
            sys,
            inst,
            out,
            accepted_exact: exact.clone(),
            exact,
            typed: vec![values::TypedScratch::default(); sys.units.len()],
            hist,
            scratch,
            mode,
            save_states,
            time: sys.scenario.start_time,
            warnings,
            initialized: false,
            forced_steps: 0,
            jumps: 0,
            cpl,
            settled: None,
            interrupt: None,
            workers,
            propagation_position,
            force_terms: jacobian::force_terms(sys),
            partial_batches: jacobian::partial_batches(sys),
            reads: values::read_plans(sys),
            read_all: false,
            always_read_all: false,
            recorded_fresh: false,
            poly_sources: step::poly_sources(sys),
            polys: sys.units.iter().map(|p| vec![(0.0, 0.0); p.outputs.len()]).collect(),
            stepped: Vec::with_capacity(sys.units.len()),
            evaluated: Vec::with_capacity(sys.couplings.len()),
        })
    }

    /// Current outputs of every unit (Strings, 64-bit integers, bytes exactly: see [`Master::exact`]).
    pub fn outputs(&self) -> &[Vec<f64>] {
        &self.out
    }

    /// The exact values of every unit's Strings, 64-bit integers and bytes, by output index.
    pub fn exact(&self) -> &[values::Exact] {
        &self.exact
    }

    /// Set the scenario's settings, initialize every unit, and resolve the initial values.
    pub fn initialize(&mut self) -> Result<(), Failure> {
        let sys = self.sys;
        let t0 = sys.scenario.start_time;
        let stop = match sys.scenario.stop {
            Stop::Time(t) => Some(t),
            Stop::Cycles { max_time, .. } => max_time,
        };
        let tol = sys.scenario.algorithm.control.as_ref().map(|c| c.rtol);
        // Every output is read while initializing (the initial point is shown whole).
        self.read_all = true;
        let r = self.initialize_all(t0, stop, tol);
        self.read_all = self.always_read_all;
        r
    }

    /// [`Master::initialize`] with every output read.
    fn initialize_all(&mut self, t0: f64, stop: Option<f64>, tol: Option<f64>) -> Result<(), Failure> {
        let sys = self.sys;
        for (i, p) in sys.units.iter().enumerate() {
            let inst = &mut self.inst[i];
            // `stop_time_defined = false`: the unit is not told the stop time.
            let unit_stop = if sys.scenario.units[i].stop_time_defined { stop } else { None };
            inst.setup_experiment(tol, t0, unit_stop)
                .map_err(Failure::Call)?;
            for (vr, _name, v) in &p.settings {
                match v {
                    Value::Real(x) => inst.set_real(&[*vr], &[*x]),
                    Value::Integer(x) => inst.set_integer(&[*vr], &[*x]),
                    Value::Boolean(x) => inst.set_boolean(&[*vr], &[*x]),
                    Value::String(x) => inst.set_string(&[*vr], &[x.as_str()]),
                    Value::Int64(x) => inst.set_int64(&[*vr], &[*x]),
                    Value::UInt64(x) => inst.set_uint64(&[*vr], &[*x]),
                    Value::Binary(x) => inst.set_binary(&[*vr], &[x.as_slice()]),
                }
                .map_err(Failure::Call)?;
            }
            inst.enter_initialization_mode().map_err(Failure::Call)?;
        }
        let alg = &sys.scenario.algorithm;
        self.propagate(t0, alg.init_tolerance, alg.init_max_iterations)?;
        for inst in &mut self.inst {
            inst.exit_initialization_mode().map_err(Failure::Call)?;
        }
        self.propagate(t0, alg.init_tolerance, alg.init_max_iterations)?;
        self.check_finite(t0)?;
        self.hist.push(t0, &self.out);
        self.accept_exact();
        self.time = t0;
        self.initialized = true;
        Ok(())
    }

    /// Run to the end, telling `observers` about every point and step.
    pub fn run(&mut self, observers: &mut [&mut dyn crate::observer::Observer]) -> Outcome {
        // With the worker pool, the whole loop runs on one of its threads
        // ([`parallel`]: jobs then cost no hand-over between threads).
        match self.workers.as_ref().map(parallel::Workers::pool) {
            Some((pool, threads)) => parallel::with_helpers_awake(&pool, threads, || self.run_here(observers)),
            None => self.run_here(observers),
        }
    }

    /// [`Master::run`] on the calling thread.
    fn run_here(&mut self, observers: &mut [&mut dyn crate::observer::Observer]) -> Outcome {
        let mut exec = Execution::start(self, observers);
        loop {
            match exec.step(observers) {
                StepOutcome::Accepted { .. } | StepOutcome::Rejected { .. } => {}
                StepOutcome::Stopped(s) => return exec.finish(s.into(), observers),
                StepOutcome::Failed(f) => return exec.finish(Status::Failed(f), observers),
            }
        }
    }

    /// Whether every unit has completed initialization.
    pub fn initialized(&self) -> bool {
        self.initialized
    }

    /// How the units' calls made from now on are timed (they are always
    /// counted; see [`crate::fmi::instance::CallStats`]).
    pub fn time_calls(&mut self, timing: crate::fmi::instance::Timing) {
        for i in &mut self.inst {
            i.stats.timing = timing;
        }
    }

    /// Per-unit call statistics.
    pub fn call_stats(&self) -> Vec<(String, crate::fmi::instance::CallStats)> {
        self.inst
            .iter()
            .map(|i| (i.name.clone(), i.stats.clone()))
            .collect()
    }

    /// Messages each unit logged since last asked (for failure reports).
    pub fn recent_logs(&self) -> Vec<(String, Vec<String>)> {
        self.inst
            .iter()
            .map(|i| {
                (
                    i.name.clone(),
                    i.take_recent()
                        .into_iter()
                        .map(|m| format!("[{}] {}", m.status, m.message))
                        .collect(),
                )
            })
            .collect()
    }

    /// `fmi2Terminate` every unit that can be terminated (errors ignored: the run is over).
    pub fn terminate_all(&mut self) {
        // Only instances that left initialization mode may be terminated.
        for i in self.inst.iter_mut().filter(|i| i.is_initialized()) {
            let _ = i.terminate();
        }
    }
}
