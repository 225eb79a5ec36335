//! Cost of the rigid inline-4's macro step and of its step-start evaluation, as the
//! `crank_train_inline` unit makes them in the shipped `scenarios/i4_1800rpm.toml`: the
//! unit's tolerances there (rtol 1e-4), macro steps of 1e-4 s (the shipped run's mean:
//! 3743 macro steps in 0.4 s), film-like main bearings and skirts through the interface
//! linearisation, a firing-like gas force with derivatives on cylinder 1 and friction on
//! every cylinder and bearing. Per macro step the unit's calls in its order:
//! `outputs_and_step_start` at the step's start inputs (its GetReal), then
//! `set_linearisation_from` and `step_from` with that start (its DoStep).
//!
//! A plain program (no timing harness), for instruction counts:
//!     valgrind --tool=callgrind cargo bench -p crank_train --bench inline_step -- STEPS
//! (or the built bench binary with `STEPS`); it prints the integrator's counts and a digest
//! of the end state, so that a speed-up that keeps the bits is seen to keep them.
use crank_train::physics::inline::{Inline, InlineLin, InlinePartials, InlinePath, InlineTrain, MAX_CYLINDERS, N_INPUTS};
use crank_train::physics::integrator::Tolerances;

fn main() {
    let steps: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(700);
    let e = Inline::e6(4, &e6_data::inline::I4_THROWS_DEG, &e6_data::inline::I4_FIRING_ORDER);
    let tol = Tolerances { rtol: 1e-4, atol_q: 1e-10, atol_v: 1e-6, max_steps: 100_000 };
    let mut t = InlineTrain::new(e, tol).unwrap();
    // the interface Jacobians a journal bearing and a skirt pass (orders of the shipped run:
    // film stiffness 2e8 N/m and damping 5e4 N s/m, skirt 1e7 N/m and 2e4 N s/m)
    let mut partials = InlinePartials::default();
    for j in 0..5 {
        partials.mb[j] = [[-2e8, 1e6, -5e4, 100.0], [-1e6, -2e8, 100.0, -5e4]];
    }
    for c in 0..4 {
        // ta - tt and ba - bt carry the lateral stiffness (set_linearisation's differences)
        partials.skirt[c] = [[5e6, 0.0, 1e4, 0.0], [-5e6, 0.0, -1e4, 0.0], [0.0, 5e6, 0.0, 1e4], [0.0, -5e6, 0.0, -1e4]];
    }
    let h = 1e-4;
    let mut o = t.outputs(&InlinePath::held([0.0; N_INPUTS]).at(0.0), &InlineLin::default()).unwrap();
    let mut evaluations = 0u64;
    let mut internal = 0u64;
    let (mut newton, mut factored, mut retried) = (0u64, 0u64, 0u64);
    for k in 0..steps {
        let tau = k as f64 * h;
        let mut value = [0.0; N_INPUTS];
        let mut derivatives = [[0.0; 3]; N_INPUTS];
        for c in 0..4 {
            // a gas force peaking at 40 kN once per 4 pi of crank (cylinder c's firing)
            let phase = t.q[0] - t.engine.firing_angle(c);
            let x = phase.rem_euclid(4.0 * std::f64::consts::PI) - 0.3;
            let w = 188.5;
            let f = 4e4 * (-x * x / 0.05).exp() + 2e3;
            value[7 * c] = f;
            derivatives[7 * c] = [4e4 * (-2.0 * x / 0.05) * (-x * x / 0.05).exp() * w, 0.0, 0.0];
            value[7 * c + 5] = 5.0 * (1e3 * tau).sin();
            value[7 * c + 6] = -20.0 * (1e3 * tau).cos();
        }
        // the films and skirts as the Jacobi master passes them: their forces at the crank
        // train's outputs of the step before (the linearisation then acts within the step)
        for j in 0..5 {
            let ([x, y], [vx, vy]) = (o.mb[j], o.mb_v[j]);
            value[7 * MAX_CYLINDERS + 3 * j] = -2e8 * x - 5e4 * vx;
            value[7 * MAX_CYLINDERS + 3 * j + 1] = -2e8 * y - 5e4 * vy;
            value[7 * MAX_CYLINDERS + 3 * j + 2] = -0.5;
        }
        for c in 0..4 {
            let y = &o.cyl[c];
            value[7 * c + 2] = -1e7 * y.e_top - 2e4 * y.de_top;
            value[7 * c + 4] = -1e7 * y.e_bot - 2e4 * y.de_bot;
        }
        let path = InlinePath { value, derivatives };
        let (_, start) = t.outputs_and_step_start(&path.at(0.0), &InlineLin::default()).unwrap();
        t.set_linearisation_from(&partials, Some(&start)).unwrap();
        o = t.step_from(h, &path, Some(start)).unwrap();
        evaluations += t.integrator.stats.evaluations as u64;
        internal += (t.integrator.stats.steps + t.integrator.stats.rejected) as u64;
        newton += t.integrator.stats.newton_iterations as u64;
        factored += t.integrator.stats.factorizations as u64;
        retried += t.integrator.stats.fresh_matrix_retries as u64;
    }
    let mut digest: u64 = 0xcbf29ce484222325;
    for x in t.q.iter().chain(&t.v).chain(&t.work) {
        for b in x.to_bits().to_le_bytes() {
            digest ^= b as u64;
            digest = digest.wrapping_mul(0x100000001b3);
        }
    }
    println!("{steps} macro steps: {internal} internal attempts, {evaluations} evaluations, {newton} Newton iterations, {factored} iteration matrices factored ({retried} BDF2 stages retried with their own), theta {:.6} rad, state digest {digest:#018x}", t.q[0]);
}
