//! Cost of the building blocks: one line-contact solve, F_5/2, F_2, F_3, a profile
//! asperity load by quadrature and in closed form.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tribology::greenwood_tripp::{f_2, f_3, f_5_2, GreenwoodTripp};
use tribology::reynolds::LineContact;

fn bench(c: &mut Criterion) {
    let lc = LineContact { radius: 0.01 };
    c.bench_function("line_contact_solve_sliding_squeeze", |b| b.iter(|| lc.solve(black_box(0.008), black_box(12.0), black_box(2e-6), black_box(-1e-3))));
    c.bench_function("f_5_2_spline", |b| b.iter(|| f_5_2(black_box(1.37))));
    c.bench_function("f_2_closed_form", |b| b.iter(|| f_2(black_box(3.1))));
    let gt = GreenwoodTripp::e6_skirt();
    c.bench_function("asperity_load_profile", |b| b.iter(|| gt.load_profile(black_box(3e-6), 0.01, 1.5e-3, 0.232)));
    c.bench_function("asperity_load_profile_closed_form", |b| b.iter(|| gt.load_profile_closed_form(black_box(3e-6), 0.01, 1.5e-3, 0.232)));
    c.bench_function("f_3_spline", |b| b.iter(|| f_3(black_box(1.37))));
}

criterion_group!(benches, bench);
criterion_main!(benches);
