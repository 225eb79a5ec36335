//! Bit pins of the inline crank train with its ideal big ends (the default), so that
//! the floating big ends (docs/model.md section 4.8) are seen to leave the ideal
//! engine's arithmetic alone: the rigid inline-4 on film-like springs, and the same
//! engine with the tuned torsional damper of `scenarios/i4_1800rpm_damper.toml`.
//! The pinned digests were recorded with the code before the floating big ends existed
//! (commit 8e5b541) and kept by every change since until the BDF2 stage started from the
//! trapezoidal stage's iteration matrix (`inline::REUSE_ITERATION_MATRIX`, branch kcrank3:
//! Newton converges to the same tolerance from another matrix, so the last bits moved;
//! the evaluations stayed 1369, and the shipped inline-4's results moved by 1.6e-7 of a
//! peak bearing load at most, docs/model.md section 4.8); re-recorded then. A change of
//! any bit of any state or output changes them.

use crank_train::physics::inline::{slope, Inline, InlineLin, InlinePath, InlineTrain, MAX_BEARINGS, MAX_CYLINDERS, N_INPUTS, W_BE};
use crank_train::physics::integrator::Tolerances;
use crank_train::physics::model::Linear2;
use crank_train::physics::torsion::Damper;

/// FNV-1a over the bits of a sequence of numbers.
fn digest(values: impl IntoIterator<Item = f64>) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for x in values {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    }
    h
}

/// The E6 inline-4 on linear films (2e8 N/m, 5e4 N s/m) and skirt springs, gas forces with
/// derivatives on every cylinder, friction torques on the bearings: 300 steps of 0.1 deg.
/// Returns the digest of the state (coordinates, velocities, work, twist) and of every
/// output, and the integrator's evaluations.
fn run(damper: bool) -> (u64, u64, u32) {
    let mut e = Inline::e6(4, &e6_data::inline::I4_THROWS_DEG, &e6_data::inline::I4_FIRING_ORDER);
    if damper {
        e.torsion.damper = Some(Damper { inertia: e6_data::inline::damper::INERTIA, stiffness: None, damping: None });
    }
    let tol = Tolerances { rtol: 1e-6, atol_q: 1e-10, atol_v: 1e-6, max_steps: 100_000 };
    let mut t = InlineTrain::new(e, tol).unwrap();
    t.lin = InlineLin { mb: [Some(Linear2::spring(2e8, 5e4)); MAX_BEARINGS], skirt: [Some(Linear2::spring(1e7, 2e4)); MAX_CYLINDERS], ..Default::default() };
    let mut loads = [0.0; N_INPUTS];
    for c in 0..4 {
        loads[7 * c] = 3e3 * (c + 1) as f64;
        loads[7 * c + 5] = 5.0;
        loads[7 * c + 6] = -20.0;
    }
    for j in 0..5 {
        loads[7 * MAX_CYLINDERS + 3 * j + 2] = -0.5;
    }
    let mut path = InlinePath::held(loads);
    path.derivatives[0] = [-3e6, 1e9, 0.0];
    let h = 0.1f64.to_radians() / 188.5;
    let mut evals = 0;
    let mut outputs = Vec::new();
    for _ in 0..300 {
        t.step(h, &path).unwrap();
        evals += t.integrator.stats.evaluations;
        let o = t.outputs(&path.at(h), &t.lin).unwrap();
        outputs.extend([o.theta, o.omega, o.kinetic_energy, o.potential_energy, o.load_torque, o.drive_torque, o.twist, o.twist_rate, o.damper_twist, o.torsion_energy, o.torsion_work, o.bending_energy]);
        outputs.extend(o.shaking_force.into_iter().chain(o.shaking_moment).chain(o.work[..W_BE].iter().copied()).chain(o.throw_twist));
        for c in &o.cyl {
            outputs.extend([c.theta, c.piston_y, c.piston_s, c.piston_v, c.piston_a, c.piston_a_kinematic, c.e_top, c.e_bot, c.de_top, c.de_bot, c.tilt]);
        }
        for j in 0..MAX_BEARINGS {
            outputs.extend(o.mb[j].into_iter().chain(o.mb_v[j]));
        }
    }
    // the coordinates and work groups that existed at 8e5b541 (everything before the
    // flywheel's slopes; the slopes and the floating big ends' come after them and stay 0
    // here)
    let existed = slope(0);
    let (q, v, w) = (&t.q[..existed], &t.v[..existed], &t.work[..W_BE]);
    let state = digest(q.iter().chain(v).chain(w).copied().chain(t.twist.phi.iter().copied()).chain(t.twist.dphi.iter().copied()).chain([t.twist.work]));
    (state, digest(outputs), evals)
}

#[test]
fn the_rigid_inline_4_is_bit_pinned() {
    let (state, outputs, evals) = run(false);
    eprintln!("rigid: state {state:#018x}, outputs {outputs:#018x}, {evals} evaluations");
    assert_eq!((state, outputs, evals), (0x74bddb42cc6122f9, 0x45ffde530cf98e15, 1369));
}

#[test]
fn the_inline_4_with_its_damper_is_bit_pinned() {
    let (state, outputs, evals) = run(true);
    eprintln!("damper: state {state:#018x}, outputs {outputs:#018x}, {evals} evaluations");
    assert_eq!((state, outputs, evals), (0x4fa0552a0c2bb98b, 0xf3210b2afdcc1ca9, 1369));
}
