//! A driver for instruction counts of the ring evaluation (callgrind: counts
//! do not depend on the machine's load, wall time does).
//!
//! `cargo run --release -p ring_pack --example instructions -- INPUTS PASSES [DUMP]`
//! evaluates every input once (which fills the film tables), then `PASSES`
//! more times, and prints the force balances per evaluation. Run it under
//! `valgrind --tool=callgrind` with two pass counts: the difference of the
//! totals divided by the difference of the evaluations is the cost of one
//! evaluation with the tables filled, free of the start-up.
//!
//! `INPUTS` is `synthetic` (the synthetic E6 cycle, 0.1 deg steps) or a
//! `results.csv`, every row: an E6 run's (`crank.piston_v, crank.piston_s,
//! combustion.p_gas, crank.piston_a_kinematic`), an inline engine's (cylinder
//! `c`: `crank.piston_v_c, crank.piston_s_c, combustion_c.p_gas,
//! crank.piston_a_kinematic_c`, as the inline-4 connects its rings), or ring
//! instances' own recorded inputs (`<ring>.u, <ring>.s, <ring>.p_gas, <ring>.a`).
//! With `DUMP` the outputs of the first pass are written in full precision
//! (`{:?}`, one line per input) to compare two builds of the physics.
use ring_pack::physics::{evaluate, synthetic_cycle_inputs, RingInputs, RingParams};
use std::hint::black_box;

fn main() {
    let mut args = std::env::args().skip(1);
    let source = args.next().expect("usage: instructions INPUTS PASSES [DUMP]");
    let passes: usize = args.next().and_then(|s| s.parse().ok()).expect("PASSES: a number of passes");
    let dump = args.next();
    let inputs = if source == "synthetic" { (0..7200).map(|k| synthetic_cycle_inputs((k as f64 * 0.1 - 360.0).to_radians())).collect() } else { read_inputs(&source) };
    let p = RingParams::default();
    let outs: Vec<_> = inputs.iter().map(|i| evaluate(&p, i, None)).collect();
    let balances: u64 = outs.iter().map(|o| o.iterations as u64).sum();
    println!("{} inputs, {:.3} force balances per evaluation, {} passes after the first", inputs.len(), balances as f64 / inputs.len() as f64, passes);
    for _ in 0..passes {
        for i in &inputs {
            black_box(evaluate(black_box(&p), black_box(i), None));
        }
    }
    if let Some(dump) = dump {
        let s: String = outs.iter().map(|o| format!("{o:?}\n")).collect();
        std::fs::write(&dump, s).unwrap_or_else(|e| panic!("{dump}: {e}"));
    }
}

/// The ring inputs of every row of a `results.csv` (module docs).
fn read_inputs(csv: &str) -> Vec<RingInputs> {
    let text = std::fs::read_to_string(csv).unwrap_or_else(|e| panic!("{csv}: {e}"));
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or_default().split(',').map(str::trim).collect();
    let col = |name: &str| head.iter().position(|h| *h == name);
    let mut sets: Vec<[usize; 4]> = Vec::new();
    if let (Some(u), Some(s), Some(p), Some(a)) = (col("crank.piston_v"), col("crank.piston_s"), col("combustion.p_gas"), col("crank.piston_a_kinematic")) {
        sets.push([u, s, p, a]);
    }
    // The inline engine: cylinder c's ring reads the crank train's piston_*_c and combustion_c.p_gas.
    for c in 1.. {
        match (col(&format!("crank.piston_v_{c}")), col(&format!("crank.piston_s_{c}")), col(&format!("combustion_{c}.p_gas")), col(&format!("crank.piston_a_kinematic_{c}"))) {
            (Some(u), Some(s), Some(p), Some(a)) => sets.push([u, s, p, a]),
            _ => break,
        }
    }
    for h in &head {
        if let Some(ring) = h.strip_suffix(".u") {
            if let (Some(u), Some(s), Some(p), Some(a)) = (col(&format!("{ring}.u")), col(&format!("{ring}.s")), col(&format!("{ring}.p_gas")), col(&format!("{ring}.a"))) {
                sets.push([u, s, p, a]);
            }
        }
    }
    assert!(!sets.is_empty(), "{csv}: no ring inputs (neither the E6 columns nor <ring>.u, .s, .p_gas, .a)");
    let rows: Vec<Vec<f64>> = lines.filter(|l| !l.trim().is_empty()).map(|l| l.split(',').map(|x| x.trim().parse().unwrap_or(f64::NAN)).collect()).collect();
    sets.iter().flat_map(|c| rows.iter().map(move |v| RingInputs { u: v[c[0]], s: v[c[1]], p_gas: v[c[2]], a: v[c[3]] })).collect()
}
