//! Rollback: every unit's state is saved (`fmi2GetFMUstate`) before each
//! attempt of a controlled step (and of every step when an FMI 3.0 unit may
//! return early in a system of several units) and restored (`fmi2SetFMUstate`) to retry it;
//! the outputs return to the last accepted point. Without every unit able to
//! save its state there is no rollback, and error control becomes the fixed
//! step `step` (`cosim check` warns).
//!
//! With the worker pool (`threads > 1`) the units save and restore at once
//! ([`super::parallel`]), the first failure in unit order reported.
//!
//! Architecture invariant: only saves and restores; never decides whether to
//! roll back (that is [`super::controller`]'s verdict).

use super::parallel::{panicked, Phase};
use super::{Failure, Master, StepMode};
use crate::fmi::{CallError, Instance};
use crate::system::System;

/// Whether a unit may return early (`early_return`) in a system where the
/// others then have to be rolled back (more than one unit): every state is
/// then saved before each step, whatever the step mode.
pub(super) fn early_return_needs_rollback(sys: &System) -> bool {
    sys.units.len() > 1 && sys.scenario.units.iter().any(|u| u.step_options.early_return)
}

/// `early_return` where it cannot be honoured: a unit that cannot roll back
/// in a system whose early returns need rollback. `Err` names both units
/// (exit 2: the scenario is refused before instantiation).
pub(super) fn check_early_return(sys: &System) -> Result<(), Failure> {
    if !early_return_needs_rollback(sys) {
        return Ok(());
    }
    // `units` and `scenario.units` are in the same order (one plan per `[[unit]]`).
    let (Some(early), Some(stuck)) = (
        sys.scenario.units.iter().position(|u| u.step_options.early_return),
        sys.units.iter().find(|p| !p.can_roll_back),
    ) else {
        return Ok(());
    };
    let unit = &sys.units[early];
    Err(Failure::Call(crate::fmi::CallError {
        instance: unit.name.clone(),
        call: if unit.fmu.md.is_fmi3() { "fmi3InstantiateCoSimulation" } else { "fmi2Instantiate" },
        status: crate::fmi::FailStatus::Error,
        time: sys.scenario.start_time,
        messages: vec![format!(
            "early_return = true on unit `{}` cannot be honoured: when it returns early the other units are rolled back to the step's start, and unit `{}` cannot save its state (its FMU does not declare canGetAndSetFMUState)",
            unit.name, stuck.name
        )],
    }))
}

/// The step mode a run can carry out: controlled steps need every unit's rollback.
pub(super) fn effective_mode(sys: &System, mode: StepMode) -> StepMode {
    let can_roll_back = sys.units.iter().all(|p| p.can_roll_back);
    match mode {
        StepMode::Controlled(_) if !can_roll_back => StepMode::Fixed(sys.scenario.algorithm.step),
        m => m,
    }
}

impl Master<'_> {
    /// Whether every unit's state is saved before each step (controlled
    /// steps, or early returns that need rollback), so that a step can be retried.
    pub(super) fn saves_states(&self) -> bool {
        self.save_states
    }

    /// Save every unit's state (controlled steps, or early returns that need rollback; a no-op otherwise).
    pub(super) fn save_states(&mut self) -> Result<(), Failure> {
        if self.save_states {
            self.every_state("fmi2GetFMUstate", |inst| inst.save_state(0))?;
        }
        Ok(())
    }

    /// `call` (a state save or restore) on every unit: in unit order, or on the
    /// worker pool ([`super::parallel`]) with the first failure in unit order.
    fn every_state(&mut self, call: &'static str, f: impl Fn(&mut Instance) -> Result<(), CallError> + Sync) -> Result<(), Failure> {
        let Some(workers) = self.workers.as_mut() else {
            for inst in &mut self.inst {
                f(inst).map_err(Failure::Call)?;
            }
            return Ok(());
        };
        let time = self.time;
        let mut jobs: Vec<(usize, &mut Instance, Result<(), CallError>)> =
            self.inst.iter_mut().enumerate().map(|(u, inst)| (u, inst, Ok(()))).collect();
        workers.run(Phase::State, &mut jobs, |j| j.0, |j| j.2 = f(j.1), |j| j.2 = Err(panicked(&j.1.name, call, time)));
        jobs.into_iter().try_for_each(|(_, _, r)| r).map_err(Failure::Call)
    }

    /// Restore every unit's saved state and the outputs of the last accepted point.
    pub(super) fn roll_back(&mut self) -> Result<(), Failure> {
        self.every_state("fmi2SetFMUstate", |inst| inst.restore_state(0))?;
        for (d, s) in self.out.iter_mut().zip(self.hist.newest()) {
            d.copy_from_slice(s);
        }
        self.restore_exact();
        Ok(())
    }
}
