//! Helpers for a unit's own tests: check the declaration, and drive a unit
//! through the same calls the FMI shell makes, without the C ABI.
//!
//! Architecture invariant: test support only; the ABI never calls into here.

use crate::spec::ModelSpec;
use crate::unit::{Ctx, StepOutcome, Store, Unit, UnitError};

/// The declaration is valid, its XML renders, and the XML reads back (with
/// the master's reader, `fmi_schema::fmi2::read`) as exactly the model
/// description it was written from, and writes again to the same text (call
/// from each unit's tests).
pub fn check_spec(spec: &ModelSpec) -> Result<String, String> {
    spec.validate()?;
    let xml = crate::xml::model_description(spec)?;
    let written = crate::xml::schema(spec, &crate::xml::guid(spec)?);
    let read = fmi_schema::fmi2::read(&xml).map_err(|e| format!("the written modelDescription.xml does not read back: {e}"))?;
    if read != written {
        return Err(format!("modelDescription.xml reads back differently from what was written:\nwritten {written:#?}\nread {read:#?}"));
    }
    if fmi_schema::fmi2::write(&read) != xml {
        return Err("modelDescription.xml read and written again is not the same text".into());
    }
    Ok(xml)
}

/// A unit with its store, stepped as the FMI shell would step it.
pub struct Harness<U: Unit> {
    /// The unit under test.
    pub unit: U,
    /// Its variables, as the FMI shell would hold them.
    pub store: Store,
    /// Its context (instance name, tolerance, logged messages).
    pub ctx: Ctx,
    /// Simulation time reached, s.
    pub time: f64,
}

impl<U: Unit> Harness<U> {
    /// Build with the declared start values, after `set` has adjusted them.
    pub fn new(set: impl FnOnce(&mut Store)) -> Result<Self, UnitError> {
        let spec = U::spec();
        let mut store = Store::from_spec(&spec);
        set(&mut store);
        let mut ctx = Ctx::new("test");
        let mut unit = U::new(&store, &mut ctx)?;
        unit.compute_outputs(0.0, &mut store, &mut ctx)?;
        Ok(Harness { unit, store, ctx, time: 0.0 })
    }
    /// One step of `h`.
    pub fn step(&mut self, h: f64) -> Result<StepOutcome, UnitError> {
        let out = self.unit.do_step(self.time, h, &mut self.store, &mut self.ctx)?;
        self.store.clear_input_derivatives();
        match out {
            StepOutcome::Completed => self.time += h,
            StepOutcome::CompletedOutputsPending => {
                // As the FMI shell does when the outputs are next read.
                self.time += h;
                self.refresh()?;
            }
            _ => {}
        }
        Ok(out)
    }
    /// Recompute outputs after inputs changed.
    pub fn refresh(&mut self) -> Result<(), UnitError> {
        self.unit.compute_outputs(self.time, &mut self.store, &mut self.ctx)
    }
}
