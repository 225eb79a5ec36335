//! `test_osc_mass1`: mass 1 of the two-mass oscillator split in two FMUs
//! (force/displacement coupling). Input: the coupling force `f_c` acting on
//! mass 1; outputs: its position `x1` and velocity `v1` (states, no direct
//! feedthrough). Declares `canInterpolateInputs`: the force over a step is the
//! Taylor polynomial of the value and derivatives the master sets.
//! The other half is `test_osc_mass2`.
//!
//! Interface-Jacobian coupling: the inputs `f_c__d_x1` and
//! `f_c__d_v1` are `df_c/dx1` and `df_c/dv1` at the step start (set by the
//! master for a `[[coupling]] force = <mass 2>, motion = <mass 1>`). When
//! either is nonzero the force over the step is
//! `f_c(tau) + f_c__d_x1 (x1 - x1(t0)) + f_c__d_v1 (v1 - v1(t0))` and the
//! step is solved exactly ([`physics::exact_linear`]), stable for any
//! stiffness; when both are zero the step is RK4 exactly as before.
//!
//! Test unit for the master; never panics.

#![forbid(unsafe_code)]
pub mod physics;

use fmu_export::{declare_variables, real, Ctx, ModelSpec, StepOutcome, Store, Unit, UnitError};
use physics::State;

declare_variables! {
    pub fn variables;
    M = real("m").parameter().start(1.0).unit("kg").describe("mass 1");
    K = real("k").parameter().start(1.0).unit("N/m").describe("spring from mass 1 to ground");
    D = real("d").parameter().start(0.0).unit("N.s/m").describe("damper from mass 1 to ground");
    X0 = real("x0").parameter().start(1.0).unit("m").describe("initial position");
    V0 = real("v0").parameter().start(0.0).unit("m/s").describe("initial velocity");
    SUBSTEPS = real("substeps").parameter().start(20.0).describe("RK4 substeps per macro step");
    F_C = real("f_c").input().start(0.0).unit("N").describe("coupling force on mass 1");
    F_C_D_X1 = real("f_c__d_x1").input().start(0.0).unit("N/m").describe("df_c/dx1 at the step start (interface-Jacobian coupling)");
    F_C_D_V1 = real("f_c__d_v1").input().start(0.0).unit("N.s/m").describe("df_c/dv1 at the step start (interface-Jacobian coupling)");
    X1 = real("x1").output().no_feedthrough().unit("m").describe("position of mass 1");
    V1 = real("v1").output().no_feedthrough().unit("m/s").describe("velocity of mass 1");
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Mass1 {
    m: f64,
    k: f64,
    d: f64,
    n: usize,
    s: State,
}

impl Unit for Mass1 {
    fn spec() -> ModelSpec {
        let mut spec = ModelSpec::new(
            "test_osc_mass1",
            env!("CARGO_CRATE_NAME"),
            "two-mass oscillator, mass 1 (test unit)",
            variables(),
        );
        spec.capabilities.can_interpolate_inputs = true;
        spec
    }

    fn new(store: &Store, _ctx: &mut Ctx) -> Result<Self, UnitError> {
        let m = store.real(M);
        if m.is_nan() || m <= 0.0 {
            return Err(UnitError::parameter("m", m, "must be > 0"));
        }
        let n = store.real(SUBSTEPS);
        if !(1.0..=1e6).contains(&n) {
            return Err(UnitError::parameter("substeps", n, "must be in 1..=1e6"));
        }
        Ok(Mass1 {
            m,
            k: store.real(K),
            d: store.real(D),
            n: n as usize,
            s: State {
                x: store.real(X0),
                v: store.real(V0),
            },
        })
    }

    fn compute_outputs(
        &mut self,
        _time: f64,
        store: &mut Store,
        _ctx: &mut Ctx,
    ) -> Result<(), UnitError> {
        store.set_real(X1, self.s.x);
        store.set_real(V1, self.s.v);
        Ok(())
    }

    fn do_step(
        &mut self,
        _time: f64,
        h: f64,
        store: &mut Store,
        _ctx: &mut Ctx,
    ) -> Result<StepOutcome, UnitError> {
        let (jx, jv) = (store.real(F_C_D_X1), store.real(F_C_D_V1));
        self.s = if jx != 0.0 || jv != 0.0 {
            let f = [
                store.real(F_C),
                store.input_derivative(F_C, 1),
                store.input_derivative(F_C, 2),
                store.input_derivative(F_C, 3),
            ];
            physics::exact_linear(self.m, self.k, self.d, [jx, jv], self.s, f, h)
        } else {
            physics::rk4(self.m, self.k, self.d, self.s, h, self.n, |tau| {
                store.input_at(F_C, tau)
            })
        };
        store.set_real(X1, self.s.x);
        store.set_real(V1, self.s.v);
        Ok(StepOutcome::Completed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_is_valid() {
        fmu_export::testing::check_spec(&Mass1::spec()).unwrap();
    }
}
