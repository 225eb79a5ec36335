//! Why a run failed after it started: one variant per cause, each carrying
//! the unit, time and numbers a failure report needs.
//!
//! Architecture invariant: plain data; nothing here calls a unit or decides
//! anything about the run.

use crate::fmi::CallError;

/// Why a run failed after it started.
#[derive(Clone, Debug, thiserror::Error, serde::Serialize)]
pub enum Failure {
    /// An FMI call returned `fmi2Error` or `fmi2Fatal` (or could not be made), with the unit's log.
    #[error("{0}")]
    Call(CallError),
    /// A unit returned a NaN or infinite output.
    #[error("{unit}: output `{variable}` is {value} at t = {time} s")]
    NonFinite {
        /// The instance name.
        unit: String,
        /// The output variable.
        variable: String,
        /// The value it returned.
        value: f64,
        /// Simulation time of the communication point, s.
        time: f64,
    },
    /// The fixed-point iteration of an algebraic loop did not converge (`init_max_iterations`, `init_tolerance`).
    #[error("algebraic loop between {units} did not converge in {iterations} iterations at t = {time} s (largest change {residual:e})")]
    LoopNotConverged {
        /// The units of the loop, comma-separated.
        units: String,
        /// Iterations made.
        iterations: u32,
        /// Largest change of a loop variable in the last iteration.
        residual: f64,
        /// Simulation time, s.
        time: f64,
    },
    /// With `on_min_step = "fail"`: the error test failed at `min_step`.
    #[error("error test failed with the smallest step {step} s at t = {time} s (error estimate {error:.3}; largest: {worst})")]
    StepTooSmall {
        /// Start of the step, s.
        time: f64,
        /// The step size tried, s (`min_step`).
        step: f64,
        /// Weighted error estimate (1 = the tolerance).
        error: f64,
        /// The connection with the largest weighted defect.
        worst: String,
        /// The unit whose output has the largest weighted defect.
        unit: String,
    },
    /// The master's own arithmetic (extrapolation) gave a non-finite input value.
    #[error("the master computed a non-finite {what} {value} for input `{unit}.{input}` at t = {time} s (from `{source_name}`): a fault of the master, not of the units")]
    MasterNonFinite {
        /// The receiving instance.
        unit: String,
        /// Its input variable.
        input: String,
        /// The connected output, `instance.variable`.
        source_name: String,
        /// `slope` or `curvature` of the extrapolation polynomial.
        what: &'static str,
        /// The value computed.
        value: f64,
        /// Start of the step, s.
        time: f64,
    },
    /// The cycle variable cannot count engine cycles (its start value, or it falls).
    #[error("cycle variable `{variable}` {why}")]
    CycleVariable {
        /// `instance.variable`.
        variable: String,
        /// Its value at the fault.
        value: f64,
        /// Simulation time, s.
        time: f64,
        /// What is wrong.
        why: String,
    },
    /// More consecutive rejections than `max_rejections`.
    #[error("{rejections} consecutive rejected steps at t = {time} s (max_rejections), the last of {step} s; {worst}")]
    TooManyRejections {
        /// Where the run is stuck, s.
        time: f64,
        /// Consecutive rejections counted.
        rejections: u32,
        /// The last step tried, s.
        step: f64,
        /// Why it was rejected: the connection with the largest weighted defect, or the unit that discarded it.
        worst: String,
    },
    /// A unit discarded a step (`fmi2Discard`) and no retry is possible (no saved state, or already at `min_step`).
    #[error("{unit}: fmi2DoStep discarded the step at t = {time} s and the step cannot be retried ({why})")]
    CannotRetry {
        /// The unit that discarded.
        unit: String,
        /// Start of the step, s.
        time: f64,
        /// Why the step cannot be retried.
        why: String,
    },
    /// The time bound came before the requested cycles were complete. The execution loop
    /// does not raise it: it ends such a run successfully with a warning
    /// ([`Stopped::TimeBeforeCycles`](crate::algorithm::Stopped::TimeBeforeCycles)).
    #[error("reached max time {time} s before completing the requested cycles")]
    MaxTime {
        /// The time reached, s.
        time: f64,
    },
}

impl Failure {
    /// Unit, FMI call and unit log messages, where known.
    pub fn context(&self) -> (Option<String>, Option<String>, f64, Vec<String>) {
        match self {
            Failure::Call(c) => (
                Some(c.instance.clone()),
                Some(c.call.to_string()),
                c.time,
                c.messages.clone(),
            ),
            Failure::NonFinite { unit, time, .. } => (
                Some(unit.clone()),
                Some("fmi2GetReal".into()),
                *time,
                vec![],
            ),
            Failure::LoopNotConverged { time, .. } | Failure::CycleVariable { time, .. } => (None, None, *time, vec![]),
            Failure::StepTooSmall { time, unit, .. } => (Some(unit.clone()), None, *time, vec![]),
            Failure::MasterNonFinite { time, .. } => (Some("master".into()), None, *time, vec![]),
            Failure::TooManyRejections { time, .. }
            | Failure::MaxTime { time } => (None, None, *time, vec![]),
            Failure::CannotRetry { unit, time, why } => (
                Some(unit.clone()),
                Some("fmi2DoStep".into()),
                *time,
                vec![why.clone()],
            ),
        }
    }
}
