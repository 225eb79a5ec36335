//! Wall time of the three-ring pack over the synthetic E6 cycle (0.1 deg
//! steps): one pack evaluation (three rings and the flows) per call, and one
//! gas step of 0.1 deg (one backward Euler sub-step with its pack evaluation
//! that decides the flanks), median of 5
//! passes, beside the single ring's evaluation.
//! `cargo run --release -p ring_pack3 --example pack3_cost` (pin it, e.g.
//! `taskset -c 1`, on a shared machine).
use ring_pack::physics::{evaluate as evaluate_single, synthetic_cycle_inputs, RingInputs, RingParams};
use ring_pack3::pack::{advance, evaluate, PackParams, PackState};
use std::hint::black_box;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let p = PackParams::default();
    let single = RingParams::default();
    let cycle: Vec<RingInputs> = (0..7200).map(|k| synthetic_cycle_inputs((k as f64 * 0.1 - 360.0).to_radians())).collect();
    let dt = 0.1f64.to_radians() / (1800.0 * std::f64::consts::PI / 30.0);
    // Warm the film tables of the three rings.
    black_box(evaluate(&p, &PackState::initial(&p), &cycle[0]));
    let (mut t_eval, mut t_gas, mut t_single) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..5 {
        let mut st = PackState::initial(&p);
        let (mut e, mut g) = (0.0, 0.0);
        for w in cycle.windows(2) {
            let t0 = Instant::now();
            black_box(evaluate(&p, &st, &w[0]));
            e += t0.elapsed().as_secs_f64();
            let (a, b) = (w[0], w[1]);
            let t0 = Instant::now();
            black_box(advance(&p, &mut st, &|t| RingInputs { p_gas: a.p_gas + (b.p_gas - a.p_gas) * t / dt, ..a }, dt));
            g += t0.elapsed().as_secs_f64();
        }
        t_eval.push(e / (cycle.len() - 1) as f64);
        t_gas.push(g / (cycle.len() - 1) as f64);
        let t0 = Instant::now();
        for i in &cycle {
            black_box(evaluate_single(&single, i, None));
        }
        t_single.push(t0.elapsed().as_secs_f64() / cycle.len() as f64);
    }
    println!("pack evaluation (3 rings + flows): median {:.1} us per call", median(t_eval) * 1e6);
    println!("gas step of 0.1 deg:               median {:.1} us per call", median(t_gas) * 1e6);
    println!("single ring (ring_pack):           median {:.1} us per call", median(t_single) * 1e6);
}
