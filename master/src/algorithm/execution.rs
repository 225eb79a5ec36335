//! The execution loop: drives the [`Master`] from initialization to the end.
//! It owns the stop criteria (stop time, cycles of the cycle variable, a unit's
//! stop request), the forced communication points (the output grid and the
//! stop time), adaptive settling ([`crate::settling`]) and the observers;
//! each [`Execution::step`] makes one attempt of a macro step and says what
//! happened ([`StepOutcome`]), and [`Execution::finish`] closes the run into
//! an [`Outcome`].
//!
//! With `cycles` the run ends at the first communication point where the
//! angle has grown by the settling plus the recorded cycles; recording starts
//! after the settling cycles (with adaptive settling, once two consecutive
//! cycles agree). Reaching the time bound first ends the run successfully,
//! with a warning saying how much of the cycles was done.
//!
//! Architecture invariant: never writes files; observers get read-only
//! views and never steer the run. Step sizes are the controller's, not
//! decided here.

use super::controller::{Controller, GiveUp, Proposal, Verdict};
use super::{Failure, Master};
use crate::fmi::instance::{Timing, TIMED_ATTEMPT_EVERY};
use crate::observer::{Observer, StepEvent, View};
use crate::scenario::{ErrorControl, Kind, Stop};
use crate::settling::{SettleReport, Settling};
use crate::system::System;
use std::time::Instant;

/// Samples per cycle of the adaptive-settling comparison (every 2 deg of an engine's 720 deg cycle).
const SETTLE_SAMPLES: usize = 360;

/// How the run ended.
#[derive(Clone, Debug, serde::Serialize)]
pub enum Status {
    /// The stop criterion was reached (stop time, or the requested cycles).
    Completed,
    /// A unit asked to stop (unit, message).
    Terminated {
        /// The instance that asked.
        unit: String,
        /// Its log messages at the request, joined by ` | `.
        message: String,
    },
    /// The run failed after it started.
    Failed(Failure),
    /// A signal (SIGINT, SIGTERM) ended the run at a communication point.
    Interrupted {
        /// The signal number (2 SIGINT, 15 SIGTERM).
        signal: i32,
    },
}

/// The run's counters.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Outcome {
    /// How the run ended.
    pub status: Status,
    /// Simulation start time, s.
    pub start_time: f64,
    /// Simulation time reached (the last accepted communication point), s.
    pub end_time: f64,
    /// Accepted macro steps, settling cycles included.
    pub macro_steps: u64,
    /// Rejected (rolled back) step attempts.
    pub rejected_steps: u64,
    /// Wall-clock time of the run, s.
    pub wall_time_s: f64,
    /// Warnings of the master (forced steps, time bound before cycles, ...), for `summary.json`.
    pub warnings: Vec<String>,
    /// Whether initialization completed (failures before are setup/parameter problems).
    pub initialized: bool,
    /// Steps accepted at `min_step` although the error test failed (discontinuities).
    pub forced_steps: u64,
    /// Steps accepted as carrying a jump of a coupling signal (`on_jump = "restart"`).
    pub jump_steps: u64,
    /// Per connection with jumps: `(name, steps that carried one)`, most first.
    pub jumps: Vec<(String, u64)>,
    /// Which coupling signals limit the step: for every connection that had the
    /// largest weighted defect at least once, `(name, accepted, rejected)` step
    /// counts, most frequent first (empty without error control).
    pub limiting: Vec<(String, u64, u64)>,
    /// Adaptive settling: how it ended and the signal its difference is of.
    pub settling: Option<(SettleReport, String)>,
}

/// Why a run stopped successfully.
#[derive(Clone, Debug, PartialEq)]
pub enum Stopped {
    /// The stop time was reached.
    StopTime,
    /// The requested cycles were completed.
    Cycles,
    /// The time bound (`stop_time`, `--stop`) came first, after `done` of the cycles.
    TimeBeforeCycles {
        /// Fraction of the requested cycles completed (0..1).
        done: f64,
    },
    /// A unit asked to stop after the last accepted step.
    Terminated {
        /// The instance that asked.
        unit: String,
        /// Its log messages at the request, joined by ` | `.
        message: String,
    },
    /// A signal asked to end the run (see [`crate::interrupt`]).
    Interrupted {
        /// The signal number (2 SIGINT, 15 SIGTERM).
        signal: i32,
    },
}

impl From<Stopped> for Status {
    fn from(s: Stopped) -> Status {
        match s {
            Stopped::Terminated { unit, message } => Status::Terminated { unit, message },
            Stopped::Interrupted { signal } => Status::Interrupted { signal },
            _ => Status::Completed,
        }
    }
}

/// Why an attempted step was rejected (the run stays at its start and retries).
#[derive(Clone, Debug, PartialEq)]
pub enum Rejection {
    /// The error test failed; the retry uses step `next`.
    ErrorTest {
        /// Weighted error estimate (above 1).
        error: f64,
        /// Step size of the retry, s.
        next: f64,
    },
    /// A unit returned early (FMI 3.0 `early_return`) at `at`, before the
    /// step's end: every unit was rolled back, and the retry ends at `at`.
    EarlyReturn {
        /// The instance that returned early (the earliest, if several did).
        unit: String,
        /// The time it stopped at, the retry's end, s.
        at: f64,
    },
    /// A unit discarded the step (`fmi2Discard`); the retry uses step `next`.
    Discarded {
        /// The instance that discarded.
        unit: String,
        /// Its log messages for the step, joined by ` | `.
        why: String,
        /// Step size of the retry, s.
        next: f64,
    },
}

/// What one [`Execution::step`] did.
#[derive(Clone, Debug)]
pub enum StepOutcome {
    /// The step of `step` was accepted; the run is at `time`.
    Accepted {
        /// Communication point reached, s.
        time: f64,
        /// Size of the accepted step, s.
        step: f64,
        /// Its weighted error estimate (`None` without one).
        error: Option<f64>,
    },
    /// The step of `step` from `time` was rejected and rolled back.
    Rejected {
        /// Start of the step, where the run still is, s.
        time: f64,
        /// Size of the rejected step, s.
        step: f64,
        /// Why it was rejected.
        why: Rejection,
    },
    /// The run is over (no step was attempted); call [`Execution::finish`].
    Stopped(Stopped),
    /// The run failed; call [`Execution::finish`].
    Failed(Failure),
}

/// A run in progress: the master, the step controller and the loop's state.
pub struct Execution<'a, 's> {
    m: &'a mut Master<'s>,
    wall: Instant,
    t0: f64,
    /// The time bound: the stop time, or the cycles' `max_time` (infinite without).
    stop_time: f64,
    /// With `cycles`: (recorded cycles, settling cycles).
    cycle: Option<(f64, f64)>,
    /// The growth of the cycle variable per cycle (`cycle_period`; NaN without a cycle).
    period: f64,
    controller: Controller,
    /// Error estimate (also reported with fixed steps when the scenario sets a tolerance).
    estimate_with: Option<ErrorControl>,
    /// The cycle variable after initialization.
    angle0: Option<f64>,
    /// Adaptive settling until it ends.
    settling: Option<Settling>,
    signal_values: Vec<f64>,
    /// Recording starts at this value of the cycle variable; the run ends at `angle_end`.
    record_from: f64,
    angle_end: f64,
    recording: bool,
    /// Index of the next output grid point.
    next_out_k: u64,
    /// Whether the last accepted point was sampled.
    last_sample: bool,
    /// The time of the last point the observers saw (the start, then each accepted point).
    last_point_time: f64,
    macro_steps: u64,
    rejected: u64,
    /// Calls of [`Execution::step`] so far (the call timing's sample, [`TIMED_ATTEMPT_EVERY`]).
    attempts_made: u64,
    /// Initialization completed and the observers were started.
    started: bool,
    /// What the next [`Execution::step`] returns without stepping.
    pending: Option<StepOutcome>,
    /// The cycle variable at the last communication point (NaN before the first).
    angle_last: f64,
}

/// Feed the current point to the settling test; its verdict once settling ends.
/// The energy criterion's kinetic energy and work follow the compared signals.
fn settle_point(sys: &System, s: &mut Settling, out: &[Vec<f64>], values: &mut [f64]) -> Option<SettleReport> {
    let (u, o) = sys.cycle_variable?;
    for (v, &(su, so)) in values
        .iter_mut()
        .zip(sys.settle_signals.iter().chain(sys.settle_energy.iter().flatten()))
    {
        *v = out[su][so];
    }
    s.point(out[u][o], values)
}

/// Whether recording has started: the cycle variable has reached `record_from` (always without cycles).
fn recording_at(sys: &System, out: &[Vec<f64>], record_from: f64) -> bool {
    match sys.cycle_variable {
        Some((u, o)) if record_from > f64::NEG_INFINITY => out[u][o] >= record_from,
        _ => true,
    }
}

impl<'a, 's> Execution<'a, 's> {
    /// Initialize `m` and tell the observers the run starts. A failed
    /// initialization is what the first [`Execution::step`] returns.
    pub fn start(m: &'a mut Master<'s>, observers: &mut [&mut dyn Observer]) -> Execution<'a, 's> {
        let wall = Instant::now();
        let sys = m.sys;
        // Outputs that feed nothing are read at recorded points only, unless an observer reads them elsewhere.
        m.always_read_all = observers.iter().any(|o| o.reads_every_output());
        let t0 = sys.scenario.start_time;
        let (stop_time, cycle) = match &sys.scenario.stop {
            Stop::Time(t) => (*t, None),
            Stop::Cycles {
                cycles,
                settle,
                max_time,
                ..
            } => (max_time.unwrap_or(f64::INFINITY), Some((*cycles, *settle))),
        };
        let controller = Controller::new(m.mode.clone(), &sys.scenario.algorithm, t0);
        let mut e = Execution {
            m,
            wall,
            t0,
            stop_time,
            cycle,
            period: sys.scenario.cycle.as_ref().map_or(f64::NAN, |c| c.period),
            controller,
            estimate_with: sys.scenario.algorithm.control.clone(),
            angle0: None,
            settling: None,
            signal_values: Vec::new(),
            record_from: f64::NEG_INFINITY,
            angle_end: f64::INFINITY,
            recording: false,
            next_out_k: 1,
            last_sample: true,
            last_point_time: t0,
            macro_steps: 0,
            attempts_made: 0,
            rejected: 0,
            started: false,
            pending: None,
            angle_last: f64::NAN,
        };
        if let Err(f) = e.m.initialize() {
            e.pending = Some(StepOutcome::Failed(f));
            return e;
        }
        let out = &e.m.out;
        let angle0 = sys.cycle_variable.map(|(u, o)| out[u][o]);
        if let (Some(a0), Some((c, s)), Some(crate::scenario::Cycle { variable, .. })) = (angle0, cycle, &sys.scenario.cycle) {
            // The cycles must be resolvable in floating point from the start angle.
            let span = (s + c) * e.period;
            if !(a0.is_finite() && ((a0 + span) - a0 - span).abs() <= 1e-6 * span) {
                e.pending = Some(StepOutcome::Failed(Failure::CycleVariable {
                    variable: format!("{}.{}", variable.0, variable.1),
                    value: a0,
                    time: t0,
                    why: format!("starts at {a0:e}, where {span:.4} of cycles cannot be counted in floating point (set its start near 0, e.g. a crank train's theta_initial)"),
                }));
                return e;
            }
        }
        // Adaptive settling: the recorded span is known once settling has ended.
        let mut settling = match (&sys.scenario.stop, angle0) {
            (Stop::Cycles { adaptive: Some(a), settle, .. }, Some(a0)) => {
                let s = Settling::new(a0, e.period, sys.settle_signals.len(), SETTLE_SAMPLES, a.tolerance, settle.ceil() as u32, a.max_cycles);
                Some(match &a.energy {
                    Some(en) => s.with_energy(en.tolerance),
                    None => s,
                })
            }
            _ => None,
        };
        let (record_from, angle_end) = match (cycle, angle0) {
            _ if settling.is_some() => (f64::INFINITY, f64::INFINITY),
            (Some((c, s)), Some(a0)) => (a0 + s * e.period, a0 + (s + c) * e.period),
            _ => (f64::NEG_INFINITY, f64::INFINITY),
        };
        let mut signal_values = vec![0.0; sys.settle_signals.len() + if sys.settle_energy.is_some() { 2 } else { 0 }];
        if let Some(s) = settling.as_mut() {
            settle_point(sys, s, out, &mut signal_values);
        }
        let recording = recording_at(sys, out, record_from);
        let view = View {
            time: t0,
            step: 0.0,
            outputs: out,
            exact: &e.m.exact,
            columns: &sys.columns,
            column_types: &sys.column_types,
            sample: true,
            recording,
            progress: Some(0.0),
        };
        for o in observers.iter_mut() {
            o.start(&sys.column_names, &view);
        }
        e.angle0 = angle0;
        e.settling = settling;
        e.signal_values = signal_values;
        e.record_from = record_from;
        e.angle_end = angle_end;
        e.recording = recording;
        e.started = true;
        e
    }

    /// The failure of initialization or of the start checks, if the run
    /// cannot take its first step.
    pub fn failed_at_start(&self) -> Option<&Failure> {
        match &self.pending {
            Some(StepOutcome::Failed(f)) if self.macro_steps == 0 => Some(f),
            _ => None,
        }
    }

    /// The master being run.
    pub fn master(&self) -> &Master<'s> {
        self.m
    }

    /// Whether the run is over at the current point, and why.
    /// The cycle variable must grow (a crank angle, a phase): a decrease (beyond
    /// rounding) ends the run saying so, instead of cycles that never end.
    fn cycle_variable_fault(&mut self) -> Option<Failure> {
        let sys = self.m.sys;
        let ((u, o), Stop::Cycles { .. }, Some(crate::scenario::Cycle { variable, .. })) = (sys.cycle_variable?, &sys.scenario.stop, &sys.scenario.cycle) else { return None };
        let (last, now) = (self.angle_last, self.m.out[u][o]);
        self.angle_last = now;
        (now < last - 1e-9 * last.abs().max(1.0)).then(|| Failure::CycleVariable {
            variable: format!("{}.{}", variable.0, variable.1),
            value: now,
            time: self.m.time,
            why: format!("decreased from {last} to {now} at t = {} s: cycles count a growing variable (a crank angle, a phase)", self.m.time),
        })
    }

    fn stop_reached(&mut self) -> Option<Stopped> {
        let sys = self.m.sys;
        let t = self.m.time;
        let stop_time = self.stop_time;
        if self.cycle.is_none() {
            return (t >= stop_time - 1e-12 * stop_time.abs().max(1.0)).then_some(Stopped::StopTime);
        }
        if let Some((u, o)) = sys.cycle_variable {
            if self.m.out[u][o] >= self.angle_end {
                if stop_time.is_finite() && t < stop_time {
                    self.m.warnings.push(format!(
                        "the requested cycles ended the run at t = {t} s, before the time bound {stop_time} s (`--stop` or max_time bounds a cycles run; it does not extend it)"
                    ));
                }
                return Some(Stopped::Cycles);
            }
        }
        if t >= stop_time {
            let done = sys
                .cycle_variable
                .zip(self.angle0)
                .map(|((u, o), a0)| (self.m.out[u][o] - a0) / self.period)
                .unwrap_or(0.0);
            self.m.warnings.push(format!(
                "stop time {stop_time} s reached after {done:.3} of the requested cycles"
            ));
            return Some(Stopped::TimeBeforeCycles { done });
        }
        None
    }

    /// The next forced communication point after `t` (an output grid point or
    /// the time bound) and whether it is on the output grid.
    fn forced_point(&self) -> (f64, bool) {
        let mut forced = self.stop_time;
        let mut grid_hit = false;
        if let Some(iv) = self.m.sys.scenario.interval {
            let tk = self.t0 + self.next_out_k as f64 * iv;
            if tk < forced {
                forced = tk;
                grid_hit = true;
            }
        }
        (forced, grid_hit)
    }

    /// Count a rejected attempt and tell the observers.
    fn rejected(&mut self, observers: &mut [&mut dyn Observer], t: f64, h: f64, error: Option<f64>) {
        self.rejected += 1;
        for o in observers.iter_mut() {
            o.step(&StepEvent {
                time: t,
                step: h,
                error,
                accepted: false,
                jump: false,
            });
        }
    }

    /// One attempt of a macro step from the current point, or why there is none.
    /// Once it has returned `Stopped` or `Failed` it returns the same again.
    pub fn step(&mut self, observers: &mut [&mut dyn Observer]) -> StepOutcome {
        // The units' calls are timed in full in the first TIMED_ATTEMPT_EVERY
        // attempts, then in one attempt of every TIMED_ATTEMPT_EVERY as a sample
        // (counted in all): reading the clock around every call cost 7 % of the
        // inline-4's run (`CallStats`).
        let k = self.attempts_made;
        self.attempts_made += 1;
        self.m.time_calls(if k < TIMED_ATTEMPT_EVERY {
            Timing::Every
        } else if k % TIMED_ATTEMPT_EVERY == 0 {
            Timing::Sample
        } else {
            Timing::Off
        });
        let o = self.attempt_step(observers);
        self.m.time_calls(Timing::Every);
        if matches!(o, StepOutcome::Stopped(_) | StepOutcome::Failed(_)) {
            self.pending = Some(o.clone());
        }
        o
    }

    fn attempt_step(&mut self, observers: &mut [&mut dyn Observer]) -> StepOutcome {
        if let Some(p) = self.pending.take() {
            return p;
        }
        if let Some(f) = self.cycle_variable_fault() {
            return StepOutcome::Failed(f);
        }
        if let Some(s) = self.stop_reached() {
            return StepOutcome::Stopped(s);
        }
        if let Some(signal) = self.m.interrupt.as_ref().and_then(|i| i.signal()) {
            return StepOutcome::Stopped(Stopped::Interrupted { signal });
        }
        let sys = self.m.sys;
        let alg = &sys.scenario.algorithm;
        let t = self.m.time;
        let (forced, grid_hit) = self.forced_point();
        let p = self.controller.propose(t, forced);
        let h = p.h;
        // Once recording, every point may be recorded: every output is read in
        // the one read of its unit, as without deferral (`values::ReadPlan`).
        self.m.read_all = self.m.always_read_all || self.recording;
        self.m.recorded_fresh = self.m.read_all;
        // The attempt saves every state first (error control, early returns).
        let attempt = match self.m.attempt(t, h) {
            Ok(a) => a,
            Err(f) => return StepOutcome::Failed(f),
        };
        if let Some((u, why)) = attempt.discarded {
            self.rejected(observers, t, h, None);
            let unit = sys.units[u].name.clone();
            if !self.controller.rolls_back() {
                let why = format!("{why}; fixed step, no rollback");
                return StepOutcome::Failed(Failure::CannotRetry { unit, time: t, why });
            }
            if let Err(f) = self.m.roll_back() {
                return StepOutcome::Failed(f);
            }
            return match self.controller.discarded(h) {
                Ok(next) => StepOutcome::Rejected {
                    time: t,
                    step: h,
                    why: Rejection::Discarded { unit, why, next },
                },
                Err(GiveUp::TooManyRejections(rejections)) => StepOutcome::Failed(Failure::TooManyRejections {
                    time: t,
                    rejections,
                    step: h,
                    worst: format!("discarded by `{unit}`: {why}"),
                }),
                Err(GiveUp::AtMinStep) => {
                    let why = format!("{why}; already at min_step");
                    StepOutcome::Failed(Failure::CannotRetry { unit, time: t, why })
                }
            };
        }
        let p = match self.early_return(observers, t, &p, &attempt.returned_early) {
            Ok(p) => p,
            Err(outcome) => return outcome,
        };
        let (h, t_new) = (p.h, p.end);
        let propagated = if let Some(stopped) = attempt.terminated_unit {
            // A unit that asked to stop accepts no more inputs: read every final
            // output, then pass them on to the other units.
            self.m
                .read_outputs(t_new, true)
                .and_then(|()| self.m.propagate_inputs_except(t_new, alg.init_tolerance, alg.init_max_iterations, Some(stopped)))
        } else if alg.kind == Kind::GaussSeidel {
            // Every unit's outputs were read right after its fmi2DoStep.
            for inst in &mut self.m.inst {
                inst.time = t_new;
            }
            self.m.propagate_inputs(t_new, alg.init_tolerance, alg.init_max_iterations)
        } else {
            self.m.propagate(t_new, alg.init_tolerance, alg.init_max_iterations)
        };
        if let Err(f) = propagated {
            return StepOutcome::Failed(f);
        }
        // The outputs that feed nothing, where the point may be recorded (recording
        // starts here); before the finiteness check, which sees them all.
        if !self.m.recorded_fresh && self.may_be_recorded() {
            if let Err(f) = self.m.read_recorded() {
                return StepOutcome::Failed(f);
            }
        }
        if let Err(f) = self.m.check_finite(t_new) {
            self.m.time = t_new;
            return StepOutcome::Failed(f);
        }
        if !sys.couplings.is_empty() {
            self.m.coupled_predictions();
        }
        let (err, limiting) = match self.estimate_with.as_ref().map(|c| self.m.error_estimate(c)) {
            Some((e, l)) => (Some(e), l),
            None => (None, None),
        };
        // Start-up: until the history holds p + 1 points the extrapolation runs at a
        // lower order than configured (`History::poly`); these steps are tested at
        // the order they ran at, like any other.
        self.controller.use_order((alg.extrapolation as usize).min(self.m.hist.len.saturating_sub(1)));
        let tested = err;
        let verdict = self.controller.judge(&p, tested, attempt.terminate.is_none());
        if let (Some(c), Some(e)) = (self.controller.control(), tested) {
            if let Verdict::Accept { jump: true, .. } = verdict {
                // A jump: no polynomial may span it (see `accept`); counted per connection.
                if let Some((u, j)) = limiting {
                    self.m.scratch[u].jumps[j] += 1;
                }
                self.m.jumps += 1;
            }
            if let Verdict::Accept { forced: true, .. } = verdict {
                // A jump (e.g. friction changing sign) does not shrink with the step:
                // step over it with the smallest step, and say so.
                self.m.forced_steps += 1;
                if self.m.forced_steps <= 20 {
                    let (worst, _) = self.m.worst_connection(c);
                    self.m.warnings.push(format!(
                        "t = {t} s: error estimate {e:.3} > 1 at min_step {h} s (a discontinuity?): step accepted; largest: {worst}"
                    ));
                }
            }
            let rejecting = !matches!(verdict, Verdict::Accept { .. });
            if let Some((u, j)) = limiting {
                self.m.scratch[u].limiting[j][rejecting as usize] += 1;
            }
            match verdict {
                Verdict::Accept { .. } => {}
                Verdict::Retry { next } => {
                    self.rejected(observers, t, h, err);
                    if let Err(f) = self.m.roll_back() {
                        return StepOutcome::Failed(f);
                    }
                    return StepOutcome::Rejected {
                        time: t,
                        step: h,
                        why: Rejection::ErrorTest { error: e, next },
                    };
                }
                Verdict::GiveUp(g) => {
                    let failure = match g {
                        GiveUp::AtMinStep => {
                            let (worst, unit) = self.m.worst_connection(c);
                            Failure::StepTooSmall { time: t, step: h, error: e, worst, unit }
                        }
                        GiveUp::TooManyRejections(rejections) => Failure::TooManyRejections {
                            time: t,
                            rejections,
                            step: h,
                            worst: format!("largest: {}", self.m.worst_connection(c).0),
                        },
                    };
                    self.rejected(observers, t, h, err);
                    return StepOutcome::Failed(failure);
                }
            }
        }
        let jump = matches!(verdict, Verdict::Accept { jump: true, .. });
        self.accept(observers, t, h, t_new, p.lands && grid_hit, err, jump);
        if let (Verdict::Accept { jump: true, .. }, Some(c)) = (verdict, self.estimate_with.as_ref()) {
            self.m.restart_history_at_jump(c);
        }
        if let Some((unit, message)) = attempt.terminate {
            self.pending = Some(StepOutcome::Stopped(Stopped::Terminated { unit, message }));
        }
        StepOutcome::Accepted {
            time: t_new,
            step: h,
            error: err,
        }
    }

    /// The units that returned early from the attempt `p` from `t`
    /// (`returned`: unit, time): the earliest time `at` before `p.end` is made
    /// a communication point of the run. When every unit stopped there the
    /// attempt is kept as the step to `at` (the proposal it amounts to is
    /// returned); else every unit is rolled back and `Err` is the rejection
    /// whose retry ends at `at`. `Ok(p)` unchanged when no unit stopped before `p.end`.
    fn early_return(&mut self, observers: &mut [&mut dyn Observer], t: f64, p: &Proposal, returned: &[(usize, f64)]) -> Result<Proposal, StepOutcome> {
        let Some((u, at)) = returned.iter().copied().filter(|&(_, at)| at < p.end).min_by(|a, b| a.1.total_cmp(&b.1)) else {
            return Ok(*p);
        };
        let sys = self.m.sys;
        let unit = sys.units[u].name.clone();
        if at <= t {
            let why = format!("fmi3DoStep from t = {t} s returned early at t = {at} s, not after the step's start (no progress)");
            return Err(StepOutcome::Failed(Failure::CannotRetry { unit, time: t, why }));
        }
        if returned.len() == sys.units.len() && returned.iter().all(|&(_, a)| a == at) {
            // Every unit is at `at`: nothing to roll back.
            return Ok(self.controller.cut_short(p, t, at));
        }
        self.rejected(observers, t, p.h, None);
        if !self.m.saves_states() {
            let why = format!("returned early at t = {at} s, and the other units cannot be rolled back to t = {t} s");
            return Err(StepOutcome::Failed(Failure::CannotRetry { unit, time: t, why }));
        }
        if let Err(f) = self.m.roll_back() {
            return Err(StepOutcome::Failed(f));
        }
        Err(match self.controller.returned_early(p, at) {
            Ok(()) => StepOutcome::Rejected { time: t, step: p.h, why: Rejection::EarlyReturn { unit, at } },
            Err(rejections) => {
                let worst = format!("`{unit}` returned early at t = {at} s, ever earlier");
                StepOutcome::Failed(Failure::TooManyRejections { time: t, rejections, step: p.h, worst })
            }
        })
    }

    /// Whether the point just propagated may be recorded, so that its
    /// deferred outputs are read (`Master::read_recorded`): recording is on
    /// there, or adaptive settling may end there (recording then starts at
    /// that point).
    fn may_be_recorded(&self) -> bool {
        let sys = self.m.sys;
        if recording_at(sys, &self.m.out, self.record_from) {
            return true;
        }
        match (&self.settling, sys.cycle_variable) {
            (Some(s), Some((u, o))) => s.may_end_at(self.m.out[u][o]),
            _ => false,
        }
    }

    /// Move the run to the accepted point `t_new` (step `h` from `t`): history,
    /// output grid, settling, recording, observers.
    #[allow(clippy::too_many_arguments)]
    fn accept(&mut self, observers: &mut [&mut dyn Observer], t: f64, h: f64, t_new: f64, on_grid: bool, err: Option<f64>, jump: bool) {
        let sys = self.m.sys;
        self.macro_steps += 1;
        self.m.time = t_new;
        for inst in &mut self.m.inst {
            inst.time = t_new;
        }
        let sample = if sys.scenario.interval.is_some() {
            if on_grid {
                self.next_out_k += 1;
                true
            } else {
                false
            }
        } else {
            true
        };
        self.last_sample = sample;
        self.last_point_time = t_new;
        if let Some(s) = self.settling.as_mut() {
            if let Some(r) = settle_point(sys, s, &self.m.out, &mut self.signal_values) {
                let cycles = self.cycle.map_or(0.0, |c| c.0);
                self.record_from = r.end_angle;
                self.angle_end = r.end_angle + cycles * self.period;
                let (su, so) = sys.settle_signals[r.signal];
                let name = format!("{}.{}", sys.units[su].name, sys.units[su].output_names[so]);
                if !r.converged {
                    let energy = match (r.kinetic_energy_change, sys.scenario.stop.energy_tolerance()) {
                        (Some(c), Some(tol)) if c > tol => format!(
                            "; the kinetic energy changed by {c:.3e} of the cycle's work (settle_energy_tolerance {tol:.1e})"
                        ),
                        _ => String::new(),
                    };
                    self.m.warnings.push(format!(
                        "not periodic after {} settling cycles: the last two differ by {:.3e} (relative, in `{name}`){energy}; more than the settling tolerances allow; recording anyway",
                        r.cycles, r.difference
                    ));
                }
                self.m.settled = Some((r, name));
                self.settling = None;
            }
        }
        self.recording = recording_at(sys, &self.m.out, self.record_from);
        if self.recording && !self.m.recorded_fresh {
            // `may_be_recorded` said no: read them now (the units are as the
            // propagation left them, so the values are those of this point).
            let read = self.m.read_recorded().and_then(|()| self.m.check_finite(t_new));
            if let Err(f) = read {
                self.pending = Some(StepOutcome::Failed(f));
            }
        }
        self.m.hist.push(t_new, &self.m.out);
        self.m.accept_exact();
        let out = &self.m.out;
        let progress = match (sys.cycle_variable, self.cycle) {
            (Some((u, o)), Some((c, _))) => self.angle0.map(|a0| {
                // While settling adaptively the end is unknown: estimate it from
                // the fewest settling cycles (progress then only ever jumps back once).
                let end = match &self.settling {
                    Some(s) => a0 + (s.min_cycles() as f64 + c) * self.period,
                    None => self.angle_end,
                };
                ((out[u][o] - a0) / (end - a0)).min(1.0)
            }),
            _ => Some((t_new - self.t0) / (self.stop_time - self.t0)),
        };
        let view = View {
            time: t_new,
            step: h,
            outputs: out,
            exact: &self.m.exact,
            columns: &sys.columns,
            column_types: &sys.column_types,
            sample,
            recording: self.recording,
            progress,
        };
        let ev = StepEvent {
            time: t,
            step: h,
            error: err,
            accepted: true,
            jump,
        };
        for o in observers.iter_mut() {
            o.step(&ev);
            o.point(&view);
        }
    }

    /// End the run with `status`: tell the observers and count.
    pub fn finish(self, status: Status, observers: &mut [&mut dyn Observer]) -> Outcome {
        let m = self.m;
        // After a failure mid-run that left the run at a new time (a step whose
        // outputs turned NaN), that last point is not a sample of its own; a
        // step that failed without advancing leaves the last accepted point.
        let sample = if self.started && matches!(status, Status::Failed(_)) && m.time != self.last_point_time {
            false
        } else {
            self.last_sample
        };
        let view = View {
            time: m.time,
            step: 0.0,
            outputs: &m.out,
            exact: &m.exact,
            columns: &m.sys.columns,
            column_types: &m.sys.column_types,
            sample,
            recording: self.recording,
            progress: Some(1.0),
        };
        for o in observers.iter_mut() {
            o.finish(&view);
        }
        Outcome {
            status,
            start_time: self.t0,
            end_time: m.time,
            macro_steps: self.macro_steps,
            rejected_steps: self.rejected,
            wall_time_s: self.wall.elapsed().as_secs_f64(),
            warnings: m.warnings.clone(),
            initialized: m.initialized,
            forced_steps: m.forced_steps,
            jump_steps: m.jumps,
            jumps: m.jump_summary(),
            limiting: m.limiting_summary(),
            settling: m.settled.clone(),
        }
    }
}
