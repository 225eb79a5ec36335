//! Wall time of one ring evaluation over the synthetic E6 cycle (0.1 deg
//! steps, default options), median of 7 passes, with the mean number of
//! force-balance solves. `cargo run --release -p ring_pack --example cost`
//! (pin it, e.g. `taskset -c 1`, on a shared machine).
use ring_pack::physics::{evaluate, synthetic_cycle_inputs, RingInputs, RingParams};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let p = RingParams::default();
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
