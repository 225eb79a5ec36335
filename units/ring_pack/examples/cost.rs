//! Wall time of one ring evaluation over the synthetic E6 cycle (0.1 deg
//! steps, default options), median of 7 passes, with the mean number of
//! force-balance solves. `cargo run --release -p ring_pack --example cost`
//! (pin it, e.g. `taskset -c 1`, on a shared machine); `-- tables` times the
//! one-time table builds instead (in full; a run fills only the chunks it
//! reaches).
//!
//! `-- replay RESULTS_CSV [DUMP]`: the same on the inputs an E6 run recorded
//! (`crank.piston_v, crank.piston_s, combustion.p_gas,
//! crank.piston_a_kinematic` of every row of its `results.csv`: the
//! operating points the coupled engine visits, which the synthetic cycle only
//! resembles), and with `DUMP` every row's outputs in full precision (`{:?}`),
//! one line per row, to compare two builds of the physics.
use ring_pack::physics::{evaluate, synthetic_cycle_inputs, RingInputs, RingParams};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    match std::env::args().nth(1).as_deref() {
        Some("tables") => return tables(),
        Some("replay") => return replay(std::env::args().nth(2).expect("replay RESULTS_CSV [DUMP]"), std::env::args().nth(3)),
        _ => {}
    }
    let p = RingParams::default();
    let t0 = Instant::now();
    black_box(evaluate(&p, &synthetic_cycle_inputs(0.3), None));
    println!("first call (builds the film tables of this parameter set): {:.1} ms", t0.elapsed().as_secs_f64() * 1e3);
    let cycle: Vec<RingInputs> = (0..7200).map(|k| synthetic_cycle_inputs((k as f64 * 0.1 - 360.0).to_radians())).collect();
    let iters: u32 = cycle.iter().map(|i| evaluate(&p, i, None).iterations).sum();
    println!("ring evaluation over the cycle: median {:.2} us per call, {:.2} force balances per call", median_us_per_call(&p, &cycle), iters as f64 / cycle.len() as f64);
}

/// Median over 7 passes of the wall time per evaluation over `inputs` \[us\].
fn median_us_per_call(p: &RingParams, inputs: &[RingInputs]) -> f64 {
    let mut t: Vec<f64> = (0..7)
        .map(|_| {
            let t0 = Instant::now();
            for i in inputs {
                black_box(evaluate(black_box(p), black_box(i), None));
            }
            t0.elapsed().as_secs_f64() / inputs.len() as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[3] * 1e6
}

/// `-- replay`: the cost on an E6 run's recorded inputs, and the dump of the outputs.
fn replay(csv: String, dump: Option<String>) {
    let text = std::fs::read_to_string(&csv).unwrap_or_else(|e| panic!("{csv}: {e}"));
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| head.iter().position(|h| h.trim() == name).unwrap_or_else(|| panic!("{csv} has no column {name}"));
    let (cu, cs, cp, ca) = (col("crank.piston_v"), col("crank.piston_s"), col("combustion.p_gas"), col("crank.piston_a_kinematic"));
    let inputs: Vec<RingInputs> = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap_or(f64::NAN)).collect();
            RingInputs { u: v[cu], s: v[cs], p_gas: v[cp], a: v[ca] }
        })
        .collect();
    let p = RingParams::default();
    let t0 = Instant::now();
    black_box(evaluate(&p, &inputs[0], None));
    println!("first call (builds the film tables of this parameter set): {:.1} ms", t0.elapsed().as_secs_f64() * 1e3);
    let outs: Vec<_> = inputs.iter().map(|i| evaluate(&p, i, None)).collect();
    let iters: u32 = outs.iter().map(|o| o.iterations).sum();
    println!("{} recorded inputs: median {:.2} us per call, {:.2} force balances per call", inputs.len(), median_us_per_call(&p, &inputs), iters as f64 / inputs.len() as f64);
    if let Some(dump) = dump {
        let s: String = outs.iter().map(|o| format!("{o:?}\n")).collect();
        std::fs::write(&dump, s).unwrap_or_else(|e| panic!("{dump}: {e}"));
    }
}

/// `-- tables`: the build time of each film table of the default ring (the
/// first also builds the Greenwood-Tripp function tables).
fn tables() {
    use tribology::average_flow::{LogTable, SteadyTable};
    let p = RingParams::default();
    let c = ring_pack::physics::face_contact(&p);
    let t0 = Instant::now();
    SteadyTable::new(c, -8.0, 1.01 * p.h_lift / p.gt.sigma + 1.0).fill();
    let t1 = Instant::now();
    let lc = p.circumference();
    let asperity = || {
        let (gt, model, radius, half, sigma) = (p.gt, p.asperity_model, p.face_radius, 0.5 * p.height, p.gt.sigma);
        let f = move |h: f64| {
            let (w, a) = gt.load_and_area(model, h * sigma, radius, half, lc);
            [w, a]
        };
        LogTable::new_many(f, -40.0, 11.0, 0.004)[0].fill();
    };
    asperity();
    let t2 = Instant::now();
    asperity();
    println!("steady film table {:?}, asperity tables with the Greenwood-Tripp functions {:?}, asperity tables alone {:?}", t1 - t0, t2 - t1, t2.elapsed());
}
