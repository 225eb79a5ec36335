//! Why a run failed after it started: one variant per cause, each carrying
//! the unit, time and numbers a failure report needs.
//!
//! Architecture invariant: plain data; nothing here calls a unit or decides
//! anything about the run.

use crate::fmi::CallError;

/// Why a run failed after it started.
#[derive(Clone, Debug, thiserror::Error, serde::Serialize)]
pub enum Failure {
    #[error("{0}")]
    Call(CallError),
    #[error("{unit}: output `{variable}` is {value} at t = {time} s")]
    NonFinite {
        unit: String,
        variable: String,
        value: f64,
        time: f64,
    },
    #[error("algebraic loop between {units} did not converge in {iterations} iterations at t = {time} s (largest change {residual:e})")]
    LoopNotConverged {
        units: String,
        iterations: u32,
        residual: f64,
        time: f64,
    },
    #[error("error test failed with the smallest step {step} s at t = {time} s (error estimate {error:.3}; largest: {worst})")]
    StepTooSmall {
        time: f64,
        step: f64,
        error: f64,
        worst: String,
        /// The unit whose output has the largest weighted defect.
        unit: String,
    },
    #[error("the master computed a non-finite {what} {value} for input `{unit}.{input}` at t = {time} s (from `{source_name}`): a fault of the master, not of the units")]
    MasterNonFinite {
        unit: String,
        input: String,
        source_name: String,
        what: &'static str,
        value: f64,
        time: f64,
    },
    #[error("cycle variable `{variable}` {why}")]
    CycleVariable { variable: String, value: f64, time: f64, why: String },
    #[error("{rejections} consecutive rejected steps at t = {time} s")]
    TooManyRejections { time: f64, rejections: u32 },
    #[error("{unit}: fmi2DoStep discarded the step at t = {time} s and the step cannot be retried ({why})")]
    CannotRetry {
        unit: String,
        time: f64,
        why: String,
    },
    #[error("reached max time {time} s before completing the requested cycles")]
    MaxTime { time: f64 },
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
