//! Wall time of one ring evaluation over the synthetic E6 cycle (0.1 deg
//! steps, default options), median of 7 passes, with the mean number of
//! force-balance solves. `cargo run --release -p ring_pack --example cost`
//! (pin it, e.g. `taskset -c 1`, on a shared machine); `-- tables` times the
//! one-time table builds instead.
use ring_pack::physics::{evaluate, synthetic_cycle_inputs, RingInputs, RingParams};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    if std::env::args().nth(1).is_some_and(|a| a == "tables") {
        return tables();
    }
    let p = RingParams::default();
    let t0 = Instant::now();
    black_box(evaluate(&p, &synthetic_cycle_inputs(0.3), None));
    println!("first call (builds the film tables of this parameter set): {:.1} ms", t0.elapsed().as_secs_f64() * 1e3);
    let cycle: Vec<RingInputs> = (0..7200).map(|k| synthetic_cycle_inputs((k as f64 * 0.1 - 360.0).to_radians())).collect();
    let iters: u32 = cycle.iter().map(|i| evaluate(&p, i, None).iterations).sum();
    let mut t: Vec<f64> = (0..7)
        .map(|_| {
            let t0 = Instant::now();
            for i in &cycle {
                black_box(evaluate(black_box(&p), black_box(i), None));
            }
            t0.elapsed().as_secs_f64() / cycle.len() as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    println!("ring evaluation over the cycle: median {:.2} us per call, {:.2} force balances per call", t[3] * 1e6, iters as f64 / cycle.len() as f64);
}

/// `-- tables`: the build time of each film table of the default ring (the
/// first also builds the Greenwood-Tripp function tables).
fn tables() {
    use tribology::average_flow::{LogTable, SteadyTable};
    let p = RingParams::default();
    let c = ring_pack::physics::face_contact(&p);
    let t0 = Instant::now();
    black_box(SteadyTable::new(c, -8.0, 1.01 * p.h_lift / p.gt.sigma + 1.0));
    let t1 = Instant::now();
    let lc = p.circumference();
    let asperity = || {
        let f = |h: f64| {
            let (w, a) = p.gt.load_and_area(p.asperity_model, h * p.gt.sigma, p.face_radius, 0.5 * p.height, lc);
            [w, a]
        };
        black_box(LogTable::new_many(f, -40.0, 11.0, 0.004))
    };
    asperity();
    let t2 = Instant::now();
    asperity();
    println!("steady film table {:?}, asperity tables with the Greenwood-Tripp functions {:?}, asperity tables alone {:?}", t1 - t0, t2 - t1, t2.elapsed());
}
