//! Shell tests: declaration, parameter checks, stepping, directional derivatives.

use super::*;
use fmu_export::testing::{check_spec, Harness};

#[test]
fn spec_is_valid_and_has_the_section_8_interface() {
    let spec = PistonSkirtUnit::spec();
    check_spec(&spec).unwrap();
    for n in ["e_top", "e_bot", "de_top", "de_bot", "u", "s"] {
        assert_eq!(spec.find(n).unwrap().causality, fmu_export::Causality::Input, "{n}");
    }
    for n in ["f_tt", "f_ta", "f_bt", "f_ba", "friction", "h_tt", "h_ta", "h_bt", "h_ba", "power_loss"] {
        assert_eq!(spec.find(n).unwrap().causality, fmu_export::Causality::Output, "{n}");
    }
    for n in ["clearance", "width", "length", "radius", "sigma", "t_liner_tdc", "t_liner_bdc", "stroke"] {
        assert_eq!(spec.find(n).unwrap().causality, fmu_export::Causality::Parameter, "{n}");
    }
    assert!(spec.capabilities.provides_directional_derivative);
}

#[test]
fn bad_parameters_are_refused() {
    assert!(matches!(Harness::<PistonSkirtUnit>::new(|s| s.set_real(CLEARANCE, -1e-6)), Err(UnitError::Parameter { .. })));
    assert!(matches!(Harness::<PistonSkirtUnit>::new(|s| s.set_real(T_LINER_TDC, 150.0)), Err(UnitError::Parameter { .. })));
    assert!(matches!(Harness::<PistonSkirtUnit>::new(|s| s.set_real(NU_PISTON, 1.5)), Err(UnitError::Parameter { .. })));
}

#[test]
fn step_outputs_are_the_physics_at_the_inputs_of_the_step_end() {
    // Stateless unit: do_step leaves the outputs pending; they are the physics at
    // whatever inputs hold when read - the held ones right after the step, the
    // new ones once the master sets the kinematics at the step end.
    let mut h = Harness::<PistonSkirtUnit>::new(|s| {
        s.set_real(E_TOP, 15e-6);
        s.set_real(E_BOT, -5e-6);
        s.set_real(U, 6.0);
        s.set_real(S, 0.03);
    })
    .unwrap();
    assert_eq!(h.step(1e-4).unwrap(), StepOutcome::CompletedOutputsPending);
    let params = h.unit.params.clone();
    let at = |u: f64| physics::evaluate(&params, &SkirtInputs { e_top: 15e-6, e_bot: -5e-6, de_top: 0.0, de_bot: 0.0, u, s: 0.03 });
    let held = at(6.0);
    assert_eq!(h.store.real(F_TT), held.contacts[0].normal_force);
    assert_eq!(h.store.real(FRICTION), held.friction);
    h.store.set_real(U, 6.01);
    h.refresh().unwrap();
    let new = at(6.01);
    assert_eq!(h.store.real(F_TT), new.contacts[0].normal_force);
    assert_eq!(h.store.real(FRICTION), new.friction);
    assert_ne!(new.friction, held.friction);
}

#[test]
#[allow(clippy::needless_range_loop)]
fn directional_derivatives_of_the_normal_forces() {
    let mut h = Harness::<PistonSkirtUnit>::new(|s| {
        s.set_real(E_TOP, 20e-6);
        s.set_real(E_BOT, -12e-6);
        s.set_real(DE_TOP, 2e-3);
        s.set_real(DE_BOT, -1e-3);
        s.set_real(U, 9.0);
        s.set_real(S, 0.04);
    })
    .unwrap();
    let forces = [F_TT, F_TA, F_BT, F_BA];
    let knowns = [E_TOP, E_BOT, DE_TOP, DE_BOT];
    let x0 = [20e-6, -12e-6, 2e-3, -1e-3, 9.0, 0.04];
    for (j, &k) in knowns.iter().enumerate() {
        let mut out = [0.0; 4];
        h.unit.directional_derivative(0.0, &mut h.store, &forces, &[k], &[1.0], &mut out, &mut h.ctx).unwrap();
        // Independent value: a wider central difference (step 1e-4 of the scale) of the physics.
        let d = if j < 2 { 1e-4 * 40e-6 } else { 1e-4 * 2e-3 };
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += d;
        xm[j] -= d;
        let (op, om) = (h.unit.eval(&xp), h.unit.eval(&xm));
        for i in 0..4 {
            let want = (op.contacts[i].normal_force - om.contacts[i].normal_force) / (2.0 * d);
            let top_edge = j % 2 == 0; // e_top, de_top drive tt and ta only
            if (i < 2) != top_edge {
                assert_eq!(out[i], 0.0, "force {i} must not depend on known {j}");
            } else {
                assert!((out[i] - want).abs() < 1e-4 * want.abs(), "dF{i}/dx{j}: {} vs {want}", out[i]);
            }
        }
    }
    // Signs: thinning the thrust film (e_top up) stiffens tt and relaxes ta.
    let mut out = [0.0; 4];
    h.unit.directional_derivative(0.0, &mut h.store, &forces, &[E_TOP], &[1.0], &mut out, &mut h.ctx).unwrap();
    assert!(out[0] > 0.0 && out[1] < 0.0);
}
