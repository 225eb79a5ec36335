//! Cost of the skirt unit per macro step: one evaluation (all four points), its
//! parts at one point, and the four `fmi2GetDirectionalDerivative` calls the
//! master makes at every step start (one per known `e_top, e_bot, de_top,
//! de_bot`, unit seed, unknowns = the four normal forces), and the analytic
//! Jacobian alone.
use criterion::{criterion_group, criterion_main, Criterion};
use fmu_export::testing::Harness;
use fmu_export::Unit;
use piston_skirt::physics::{contact, evaluate, evaluate_with_states, jacobian, SkirtInputs, SkirtParams};
use piston_skirt::{PistonSkirtUnit, DE_BOT, DE_TOP, E_BOT, E_TOP, F_BA, F_BT, F_TA, F_TT, INPUTS};
use std::hint::black_box;
use tribology::friction::shear_force_per_width;
use tribology::reynolds::LineContact;

fn bench(c: &mut Criterion) {
    let p = SkirtParams::default();
    let i = SkirtInputs { e_top: 22e-6, e_bot: -15e-6, de_top: 3e-3, de_bot: -2e-3, u: 9.5, s: 0.05 };
    c.bench_function("skirt_evaluate_four_points", |b| b.iter(|| evaluate(black_box(&p), black_box(&i))));
    let thin = SkirtInputs { e_top: 38.5e-6, e_bot: -37e-6, de_top: 1e-3, de_bot: -1e-3, u: 14.0, s: 0.05 };
    c.bench_function("skirt_evaluate_four_points_mixed_regime", |b| b.iter(|| evaluate(black_box(&p), black_box(&thin))));

    // The analytic 4x6 Jacobian: solved from scratch, and from the states of an evaluation.
    for (name, x) in [("typical", &i), ("mixed_regime", &thin)] {
        c.bench_function(&format!("skirt_jacobian_from_scratch_{name}"), |b| b.iter(|| jacobian(black_box(&p), black_box(x), None)));
        let (_, st) = evaluate_with_states(&p, x);
        c.bench_function(&format!("skirt_jacobian_from_evaluation_states_{name}"), |b| b.iter(|| jacobian(black_box(&p), black_box(x), Some(&st))));
    }

    // Parts of one contact point (thin film, asperity contact, Eyring shear).
    let eta = p.vogel.viscosity(p.liner.at(0.05));
    let (h, hd) = (2.5e-6, -1e-3);
    c.bench_function("skirt_contact_one_point_thin", |b| b.iter(|| contact(black_box(&p), eta, 14.0, black_box(h), hd)));
    let lc = LineContact { radius: p.radius };
    c.bench_function("skirt_part_reynolds_solve", |b| b.iter(|| lc.solve(eta, 14.0, black_box(h), hd)));
    let sol = lc.solve(eta, 14.0, h, hd);
    c.bench_function("skirt_part_shear", |b| b.iter(|| shear_force_per_width(p.shear, black_box(&sol), 0.5 * p.length, p.boundary.tau0)));
    c.bench_function("skirt_part_asperity_load_and_area", |b| {
        b.iter(|| p.gt.load_and_area_closed_form(p.asperity_model, black_box(h), p.radius, 0.5 * p.length, p.width))
    });
    // The former path: the 64-point quadrature of each profile integral.
    c.bench_function("skirt_part_asperity_load_and_area_quadrature", |b| {
        b.iter(|| p.gt.load_and_area(p.asperity_model, black_box(h), p.radius, 0.5 * p.length, p.width))
    });

    // The master's step-start sequence: set the inputs, read the outputs, then the four columns.
    for (name, x) in [("typical", [22e-6, -15e-6, 3e-3, -2e-3, 9.5, 0.05]), ("mixed_regime", [38.5e-6, -37e-6, 1e-3, -1e-3, 14.0, 0.05])] {
        // Reference: the cost of the former central-difference implementation (two full
        // evaluations per call, plus the output evaluation) under the same machine load.
        let pr = SkirtParams::default();
        let inp = |x: [f64; 6]| SkirtInputs { e_top: x[0], e_bot: x[1], de_top: x[2], de_bot: x[3], u: x[4], s: x[5] };
        c.bench_function(&format!("skirt_step_reference_9_full_evaluations_{name}"), |b| {
            b.iter(|| {
                let mut acc = evaluate(&pr, black_box(&inp(x))).contacts[0].normal_force;
                for j in 0..4 {
                    for sgn in [1.0, -1.0] {
                        let mut xx = x;
                        xx[j] += sgn * 1e-6 * if j < 2 { 40e-6 } else { 1e-3 };
                        acc += evaluate(&pr, black_box(&inp(xx))).contacts[0].normal_force;
                    }
                }
                black_box(acc)
            })
        });
        let mut hn = Harness::<PistonSkirtUnit>::new(|_| {}).unwrap();
        let forces = [F_TT, F_TA, F_BT, F_BA];
        let knowns = [E_TOP, E_BOT, DE_TOP, DE_BOT];
        let mut k = 0u64;
        c.bench_function(&format!("skirt_step_outputs_plus_4_directional_derivatives_{name}"), |b| {
            b.iter(|| {
                // A new input point each iteration (no cache carried over between steps).
                k += 1;
                let mut xi = x;
                xi[4] += 1e-9 * (k % 1000) as f64;
                for (vr, v) in INPUTS.iter().zip(xi) {
                    hn.store.set_real(*vr, v);
                }
                hn.unit.compute_outputs(0.0, &mut hn.store, &mut hn.ctx).unwrap();
                let mut out = [[0.0; 4]; 4];
                for (j, &kn) in knowns.iter().enumerate() {
                    hn.unit.directional_derivative(0.0, &mut hn.store, &forces, &[kn], &[1.0], &mut out[j], &mut hn.ctx).unwrap();
                }
                black_box(out)
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
