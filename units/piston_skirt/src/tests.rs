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

/// All outputs, in `output_values` order.
fn all_outputs() -> Vec<Vr> {
    output_values(&SkirtOutputs::default()).iter().map(|(v, _)| *v).collect()
}

/// Outputs served by the analytic Jacobian (the others by a central difference).
const FAST: [Vr; 10] = [F_TT, F_TA, F_BT, F_BA, H_TT, H_TA, H_BT, H_BA, LATERAL_FORCE, ASPERITY_LOAD];

/// Independent value: Richardson-extrapolated central difference `(4 D(t/2) - D(t))/3`
/// of the full evaluation along the input direction `dx`, for every output.
fn richardson_along(unit: &PistonSkirtUnit, x0: [f64; 6], dx: [f64; 6], t: f64) -> Vec<f64> {
    let at = |s: f64| {
        let x: [f64; 6] = std::array::from_fn(|i| x0[i] + s * dx[i]);
        output_values(&unit.eval(&x)).map(|(_, v)| v)
    };
    let d = |t: f64| -> Vec<f64> { at(t).iter().zip(at(-t)).map(|(p, m)| (p - m) / (2.0 * t)).collect() };
    d(0.5 * t).iter().zip(d(t)).map(|(h, f)| (4.0 * h - f) / 3.0).collect()
}

fn harness_at(x: [f64; 6]) -> Harness<PistonSkirtUnit> {
    Harness::<PistonSkirtUnit>::new(|s| {
        for (vr, v) in INPUTS.iter().zip(x) {
            s.set_real(*vr, v);
        }
    })
    .unwrap()
}

/// Thin film with asperity contact on the thrust side of the top edge, a
/// negative sliding speed, squeeze on both edges, inside the stroke.
const X_THIN: [f64; 6] = [36e-6, -37.5e-6, 2e-3, -1e-3, -9.0, 0.04];

#[test]
fn every_column_of_every_output_matches_differences_of_the_full_evaluation() {
    // Reference: Richardson differences of `eval` (all four points) per input.
    // Fast outputs (analytic Jacobian) to 1e-7, the others (a central difference
    // with step 1e-6 of the input's scale inside the unit) to 1e-5.
    for x in [X_THIN, [5e-6, -8e-6, 3e-3, -2e-3, 12.0, 0.07], [20e-6, -25e-6, 4e-3, -3e-3, 0.8, 0.001]] {
        let mut h = harness_at(x);
        let outs = all_outputs();
        let steps = [1e-9, 1e-9, 1e-6, 1e-6, 1e-3 * x[4].abs().max(1e-2), 1e-4];
        let o0 = output_values(&h.unit.eval(&x));
        for (c, &known) in INPUTS.iter().enumerate() {
            let mut got = vec![0.0; outs.len()];
            h.unit.directional_derivative(0.0, &mut h.store, &outs, &[known], &[1.0], &mut got, &mut h.ctx).unwrap();
            let mut dx = [0.0; 6];
            dx[c] = 1.0;
            let want = richardson_along(&h.unit, x, dx, steps[c]);
            for (k, &vr) in outs.iter().enumerate() {
                // Reference noise: the rupture angle's 1e-14 root tolerance (derivatives module tests).
                let noise = 1e-11 * o0[k].1.abs() / steps[c];
                let rel = if FAST.contains(&vr) { 1e-7 } else { 1e-5 };
                assert!((got[k] - want[k]).abs() <= rel * want[k].abs() + noise, "x {x:?}: d out {} / d in {c}: {} vs {}", vr.0, got[k], want[k]);
            }
        }
    }
}

#[test]
fn arbitrary_seeds_repeated_knowns_and_mixed_unknowns() {
    // A seed over several knowns (e_top twice: the seeds add, FMI 2.0 sec. 2.1.9)
    // for a mix of fast and slow unknowns, against the Richardson difference
    // along the same input direction.
    let mut h = harness_at(X_THIN);
    let knowns = [U, E_TOP, S, DE_BOT, E_TOP, E_BOT];
    let seed = [0.3, 2e-6, -1e-3, 4e-4, 1e-6, -5e-7];
    let dx = [3e-6, -5e-7, 0.0, 4e-4, 0.3, -1e-3]; // the same direction on the input vector
    let unknowns = [FRICTION, F_TT, H_MIN, LATERAL_FORCE, F_BA, POWER_LOSS, H_TA, ASPERITY_LOAD, F_TA];
    let mut got = [0.0; 9];
    h.unit.directional_derivative(0.0, &mut h.store, &unknowns, &knowns, &seed, &mut got, &mut h.ctx).unwrap();
    let want_all = richardson_along(&h.unit, X_THIN, dx, 1e-3);
    let outs = all_outputs();
    for (k, vr) in unknowns.iter().enumerate() {
        let want = want_all[outs.iter().position(|v| v == vr).unwrap()];
        let rel = if FAST.contains(vr) { 1e-7 } else { 1e-5 };
        assert!((got[k] - want).abs() <= rel * want.abs() + 1e-12, "unknown {}: {} vs {want}", vr.0, got[k]);
    }
    // Films are exactly linear: dh_ta = de_top.
    assert_eq!(got[6], 3e-6);
    // A zero seed gives zeros without evaluating anything.
    let mut z = [1.0; 3];
    h.unit.directional_derivative(0.0, &mut h.store, &[F_TT, FRICTION, H_MIN], &[U], &[0.0], &mut z, &mut h.ctx).unwrap();
    assert_eq!(z, [0.0; 3]);
}

#[test]
fn the_four_master_calls_build_the_jacobian_once_and_equal_an_uncached_unit() {
    // The master's step start: outputs read at the new inputs, then one call per
    // known with a unit seed. The first call builds and caches the Jacobian; all
    // four columns are bit-identical to a unit without a cache (reference:
    // physics::jacobian solved from scratch).
    let mut h = harness_at(X_THIN);
    let forces = [F_TT, F_TA, F_BT, F_BA];
    let knowns = [E_TOP, E_BOT, DE_TOP, DE_BOT];
    assert!(!h.unit.has_cached_jacobian(&X_THIN));
    let want = physics::jacobian(&h.unit.params, &to_inputs(&X_THIN), None);
    for (c, &k) in knowns.iter().enumerate() {
        let mut out = [0.0; 4];
        h.unit.directional_derivative(0.0, &mut h.store, &forces, &[k], &[1.0], &mut out, &mut h.ctx).unwrap();
        assert!(h.unit.has_cached_jacobian(&X_THIN));
        let mut fresh = PistonSkirtUnit::with_params(h.unit.params.clone());
        let mut out2 = [0.0; 4];
        fresh.directional_derivative(0.0, &mut h.store, &forces, &[k], &[1.0], &mut out2, &mut h.ctx).unwrap();
        for i in 0..4 {
            assert_eq!(out[i].to_bits(), want.normal_force[i][c].to_bits());
            assert_eq!(out[i].to_bits(), out2[i].to_bits());
        }
    }
}

#[test]
fn the_cache_never_answers_for_other_inputs() {
    // New inputs set without reading the outputs: the derivative must be that at
    // the new inputs (reference: an uncached unit there), not the cached one.
    let mut h = harness_at(X_THIN);
    let mut out = [0.0; 2];
    h.unit.directional_derivative(0.0, &mut h.store, &[F_TT, F_TA], &[E_TOP], &[1.0], &mut out, &mut h.ctx).unwrap();
    let x1 = [30e-6, -37.5e-6, 2e-3, -1e-3, -9.0, 0.04];
    h.store.set_real(E_TOP, x1[0]);
    let mut out1 = [0.0; 2];
    h.unit.directional_derivative(0.0, &mut h.store, &[F_TT, F_TA], &[E_TOP], &[1.0], &mut out1, &mut h.ctx).unwrap();
    let want = physics::jacobian(&h.unit.params, &to_inputs(&x1), None);
    assert_eq!(out1, [want.normal_force[0][0], want.normal_force[1][0]]);
    assert_ne!(out1, out);
    // Back at the first point (outputs read there): the first values again, bit for bit.
    h.store.set_real(E_TOP, X_THIN[0]);
    h.refresh().unwrap();
    let mut out2 = [0.0; 2];
    h.unit.directional_derivative(0.0, &mut h.store, &[F_TT, F_TA], &[E_TOP], &[1.0], &mut out2, &mut h.ctx).unwrap();
    assert_eq!(out2.map(f64::to_bits), out.map(f64::to_bits));
}

#[test]
fn a_second_read_at_the_same_inputs_writes_the_cached_outputs_and_new_inputs_solve_afresh() {
    // The shell marks the outputs stale after every step and every input set; at
    // unchanged inputs the unit writes its cached outputs (no new solve), which are
    // bit for bit the physics there (reference: physics::evaluate), and any other
    // input bits evaluate afresh.
    let mut h = harness_at(X_THIN);
    let outs = all_outputs();
    assert!(h.unit.has_cached_outputs(&X_THIN));
    let want = output_values(&physics::evaluate(&h.unit.params, &to_inputs(&X_THIN)));
    // Clobber the store's outputs: the cached read must write every one of them back.
    for &vr in &outs {
        h.store.set_real(vr, f64::NAN);
    }
    assert_eq!(h.step(1e-4).unwrap(), StepOutcome::CompletedOutputsPending);
    for (vr, v) in want {
        assert_eq!(h.store.real(vr).to_bits(), v.to_bits(), "output {}", vr.0);
    }
    // A change in the last bit of one input: a new evaluation, not the cached one.
    let mut x1 = X_THIN;
    x1[4] = f64::from_bits(X_THIN[4].to_bits() + 1);
    h.store.set_real(U, x1[4]);
    assert!(!h.unit.has_cached_outputs(&x1));
    h.refresh().unwrap();
    assert!(h.unit.has_cached_outputs(&x1));
    for (vr, v) in output_values(&physics::evaluate(&h.unit.params, &to_inputs(&x1))) {
        assert_eq!(h.store.real(vr).to_bits(), v.to_bits(), "output {}", vr.0);
    }
}

#[test]
fn serialized_state_with_a_warm_cache_restores_bit_identically() {
    // FMU-state round trip (the shell serializes the unit with postcard): the
    // restored unit, a clone, and a unit whose cache was cleared all give the same
    // bits for outputs and derivatives.
    let mut h = harness_at(X_THIN);
    let outs = all_outputs();
    let mut before = vec![0.0; outs.len()];
    h.unit.directional_derivative(0.0, &mut h.store, &outs, &[DE_TOP, U], &[1.0, 0.5], &mut before, &mut h.ctx).unwrap();
    let bytes = postcard::to_stdvec(&h.unit).unwrap();
    let restored: PistonSkirtUnit = postcard::from_bytes(&bytes).unwrap();
    assert!(restored.has_cached_jacobian(&X_THIN));
    let mut cold = h.unit.clone();
    cold.clear_cache();
    for mut u in [restored, h.unit.clone(), cold] {
        let mut after = vec![0.0; outs.len()];
        u.directional_derivative(0.0, &mut h.store, &outs, &[DE_TOP, U], &[1.0, 0.5], &mut after, &mut h.ctx).unwrap();
        assert_eq!(after.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), before.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
        let mut s2 = h.store.clone();
        u.compute_outputs(0.0, &mut s2, &mut h.ctx).unwrap();
        for &vr in &outs {
            assert_eq!(s2.real(vr).to_bits(), h.store.real(vr).to_bits());
        }
    }
}

#[test]
fn directional_derivative_requests_of_non_variables_are_refused() {
    let mut h = harness_at(X_THIN);
    let mut out = [0.0];
    // An input as unknown, an output as known.
    assert!(h.unit.directional_derivative(0.0, &mut h.store, &[U], &[E_TOP], &[1.0], &mut out, &mut h.ctx).is_err());
    assert!(h.unit.directional_derivative(0.0, &mut h.store, &[F_TT], &[F_TA], &[1.0], &mut out, &mut h.ctx).is_err());
}
