//! Rollback: every unit's state is saved (`fmi2GetFMUstate`) before each
//! attempt of a controlled step and restored (`fmi2SetFMUstate`) to retry it;
//! the outputs return to the last accepted point. Without every unit able to
//! save its state there is no rollback, and error control becomes the fixed
//! step `step` (`cosim check` warns).
//!
//! Architecture invariant: only saves and restores; never decides whether to
//! roll back (that is [`super::controller`]'s verdict).

use super::{Failure, Master, StepMode};
use crate::system::System;

/// The step mode a run can carry out: controlled steps need every unit's rollback.
pub(super) fn effective_mode(sys: &System, mode: StepMode) -> StepMode {
    let can_roll_back = sys.units.iter().all(|p| p.can_roll_back);
    match mode {
        StepMode::Controlled(_) if !can_roll_back => StepMode::Fixed(sys.scenario.algorithm.step),
        m => m,
    }
}

impl Master<'_> {
    /// Save every unit's state (controlled steps only; a no-op otherwise).
    pub(super) fn save_states(&mut self) -> Result<(), Failure> {
        if self.save_states {
            for inst in &mut self.inst {
                inst.save_state(0).map_err(Failure::Call)?;
            }
        }
        Ok(())
    }

    /// Restore every unit's saved state and the outputs of the last accepted point.
    pub(super) fn roll_back(&mut self) -> Result<(), Failure> {
        for inst in &mut self.inst {
            inst.restore_state(0).map_err(Failure::Call)?;
        }
        for (d, s) in self.out.iter_mut().zip(self.hist.newest()) {
            d.copy_from_slice(s);
        }
        self.restore_exact();
        Ok(())
    }
}
