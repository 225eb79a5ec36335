//! `test_osc_mass2`: mass 2 and the coupling spring-damper of the two-mass
//! oscillator split in two FMUs. Inputs: position `x1` and velocity `v1` of
//! mass 1; outputs: the coupling force `f_c` on mass 1 (direct feedthrough
//! from `x1`, `v1`) and the position `x2` and velocity `v2` of mass 2 (states).
//! Provides directional derivatives of `f_c` (exact: `-kc`, `-dc`) for
//! interface-Jacobian coupling, and interpolates inputs.
//!
//! Stiff variant (the master's `tests/coupling.rs`): `kc = 1e8`,
//! `dc = 1e4` set as parameters; the explicit RK4 of mass 2 then needs
//! `h / substeps < 2.8 / |lambda|` with `lambda` the eigenvalues of
//! `(k + kc)/m, (d + dc)/m` (raise `substeps` for a light mass 2). With a
//! `[[coupling]] force = <this>, motion = <mass 1>` the far end of the link
//! (mass 2) is frozen during mass 1's step, so the method suits a heavy mass 2
//! (see the limits in the master's `coupling` module).
//!
//! Test unit for the master; never panics.

#![forbid(unsafe_code)]
pub mod physics;

use fmu_export::{
    declare_variables, real, Ctx, ModelSpec, StepOutcome, Store, Unit, UnitError, Vr,
};
use physics::{Params, State};

declare_variables! {
    pub fn variables;
    M = real("m").parameter().start(1.0).unit("kg").describe("mass 2");
    K = real("k").parameter().start(1.0).unit("N/m").describe("spring from mass 2 to ground");
    D = real("d").parameter().start(0.0).unit("N.s/m").describe("damper from mass 2 to ground");
    KC = real("kc").parameter().start(1.0).unit("N/m").describe("coupling spring");
    DC = real("dc").parameter().start(0.0).unit("N.s/m").describe("coupling damper");
    X0 = real("x0").parameter().start(0.0).unit("m").describe("initial position");
    V0 = real("v0").parameter().start(0.0).unit("m/s").describe("initial velocity");
    SUBSTEPS = real("substeps").parameter().start(20.0).describe("RK4 substeps per macro step");
    X1 = real("x1").input().start(0.0).unit("m").describe("position of mass 1");
    V1 = real("v1").input().start(0.0).unit("m/s").describe("velocity of mass 1");
    F_C = real("f_c").output().depends_on(&["x1", "v1"]).unit("N").describe("coupling force on mass 1");
    X2 = real("x2").output().no_feedthrough().unit("m").describe("position of mass 2");
    V2 = real("v2").output().no_feedthrough().unit("m/s").describe("velocity of mass 2");
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Mass2 {
    p: Params,
    n: usize,
    s: State,
}

impl Mass2 {
    fn write(&self, store: &mut Store) {
        store.set_real(
            F_C,
            physics::coupling_force(&self.p, self.s, store.real(X1), store.real(V1)),
        );
        store.set_real(X2, self.s.x);
        store.set_real(V2, self.s.v);
    }
}

impl Unit for Mass2 {
    fn spec() -> ModelSpec {
        let mut spec = ModelSpec::new(
            "test_osc_mass2",
            env!("CARGO_CRATE_NAME"),
            "two-mass oscillator, mass 2 and coupling (test unit)",
            variables(),
        );
        spec.capabilities.can_interpolate_inputs = true;
        spec.capabilities.provides_directional_derivative = true;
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
        let p = Params {
            m,
            k: store.real(K),
            d: store.real(D),
            kc: store.real(KC),
            dc: store.real(DC),
        };
        Ok(Mass2 {
            p,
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
        self.write(store);
        Ok(())
    }

    fn do_step(
        &mut self,
        _time: f64,
        h: f64,
        store: &mut Store,
        _ctx: &mut Ctx,
    ) -> Result<StepOutcome, UnitError> {
        let st: &Store = store;
        self.s = physics::rk4(
            &self.p,
            self.s,
            h,
            self.n,
            |tau| st.input_at(X1, tau),
            |tau| st.input_at(V1, tau),
        );
        // Outputs at the step end, with the inputs as extrapolated to the step end.
        let (x1, v1) = (store.input_at(X1, h), store.input_at(V1, h));
        store.set_real(F_C, physics::coupling_force(&self.p, self.s, x1, v1));
        store.set_real(X2, self.s.x);
        store.set_real(V2, self.s.v);
        Ok(StepOutcome::Completed)
    }

    fn directional_derivative(
        &mut self,
        _time: f64,
        _store: &mut Store,
        unknowns: &[Vr],
        knowns: &[Vr],
        seed: &[f64],
        out: &mut [f64],
        _ctx: &mut Ctx,
    ) -> Result<(), UnitError> {
        for (o, &u) in out.iter_mut().zip(unknowns) {
            *o = 0.0;
            for (&k, &s) in knowns.iter().zip(seed) {
                let dfdk = match (u, k) {
                    (F_C, X1) => -self.p.kc,
                    (F_C, V1) => -self.p.dc,
                    _ => 0.0,
                };
                *o += dfdk * s;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_is_valid() {
        fmu_export::testing::check_spec(&Mass2::spec()).unwrap();
    }
}
