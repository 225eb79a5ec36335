//! `test_types`: a unit with an input and outputs of each FMI 2.0 type the
//! exporter declares (Real, Integer, Boolean, String), for the master's tests
//! of typed connections, start values, `--set` and `results.csv`:
//!
//! - `y = x` (Real, feedthrough), `n_out = n + 1` (Integer), `not_b = !b`
//!   (Boolean), `text = s + "!"` (String): all feedthrough;
//! - `steps` (Integer, no feedthrough): the number of steps taken;
//! - `stair` (Integer, no feedthrough): `floor(t / stair_period)`, a
//!   signal that jumps.
//!
//! Never panics.

#![forbid(unsafe_code)]
use fmu_export::{boolean, declare_variables, integer, real, string, Ctx, ModelSpec, StepOutcome, Store, Unit, UnitError};

declare_variables! {
    pub fn variables;
    STAIR_PERIOD = real("stair_period").parameter().start(0.25).unit("s").min(1e-3).max(10.0).describe("period of `stair` (min and max for the master's range checks)");
    X = real("x").input().start(0.0).describe("Real input");
    N = integer("n").input().start_int(0).describe("Integer input");
    B = boolean("b").input().start_bool(false).describe("Boolean input");
    S = string("s").input().start_str("").describe("String input");
    Y = real("y").output().depends_on(&["x"]).describe("x");
    N_OUT = integer("n_out").output().depends_on(&["n"]).describe("n + 1");
    NOT_B = boolean("not_b").output().depends_on(&["b"]).describe("not b");
    TEXT = string("text").output().depends_on(&["s"]).describe("s followed by !");
    STEPS = integer("steps").output().no_feedthrough().describe("steps taken");
    STAIR = integer("stair").output().no_feedthrough().describe("floor(t / stair_period)");
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Types {
    period: f64,
    steps: i32,
    time: f64,
}

impl Unit for Types {
    fn spec() -> ModelSpec {
        ModelSpec::new("test_types", env!("CARGO_CRATE_NAME"), "an input and outputs of every type (test unit)", variables())
    }

    fn new(store: &Store, _ctx: &mut Ctx) -> Result<Self, UnitError> {
        let period = store.real(STAIR_PERIOD);
        if !(period > 0.0) {
            return Err(UnitError::Parameter { name: "stair_period".into(), value: period.to_string(), reason: "must be positive".into() });
        }
        Ok(Types { period, steps: 0, time: 0.0 })
    }

    fn compute_outputs(&mut self, time: f64, store: &mut Store, _ctx: &mut Ctx) -> Result<(), UnitError> {
        store.set_real(Y, store.real(X));
        store.set_integer(N_OUT, store.integer(N).saturating_add(1));
        store.set_boolean(NOT_B, !store.boolean(B));
        let text = format!("{}!", store.string(S));
        store.set_string(TEXT, &text);
        store.set_integer(STEPS, self.steps);
        // A small tolerance so that a step ending on a stair edge counts as past it.
        store.set_integer(STAIR, ((time + 1e-12) / self.period).floor() as i32);
        Ok(())
    }

    fn do_step(&mut self, time: f64, h: f64, store: &mut Store, ctx: &mut Ctx) -> Result<StepOutcome, UnitError> {
        self.steps += 1;
        self.time = time + h;
        self.compute_outputs(time + h, store, ctx)?;
        Ok(StepOutcome::Completed)
    }
}
