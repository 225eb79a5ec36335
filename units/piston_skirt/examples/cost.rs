//! Cost of the skirt unit per macro step along a recorded E6 trajectory: the
//! master's sequence at every step (set the six inputs, read the outputs, four
//! `fmi2GetDirectionalDerivative` columns of the normal forces), replayed on
//! the kinematics of an E6 run's `results.csv` (`crank.piston_*` columns), with
//! one midpoint between consecutive rows (the run's macro steps are about
//! twice as fine as its output interval). Prints the median time per step of 7
//! passes and a checksum of every output and Jacobian column, so two builds
//! can be compared for identical results:
//!
//!     cargo run --release -p cosim -- run scenarios/e6_1800rpm_coupled.toml --out out/e6
//!     taskset -c 1 cargo run --release -p piston_skirt --example skirt_cost -- out/e6/results.csv
//!
//! (`-- out/e6/results.csv 7 values.bin` also writes every value read, to compare
//! two builds value by value.) The `results.csv` of an inline-4 run
//! (`scenarios/i4_1800rpm.toml`) works too: its four pistons are replayed in turn.
use fmu_export::testing::Harness;
use fmu_export::Unit;
use piston_skirt::{PistonSkirtUnit, DE_BOT, DE_TOP, E_BOT, E_TOP, F_BA, F_BT, F_TA, F_TT, INPUTS};
use std::hint::black_box;
use std::time::Instant;

/// The skirt's inputs `[e_top, e_bot, de_top, de_bot, u, s]` at every row of
/// `results.csv`, with a linear midpoint inserted between rows. An E6 run has
/// one piston (`crank.piston_e_top`, ...); an inline-4 run has four
/// (`crank.piston_e_top_1` .. `_4`): their traces are replayed one after the other.
fn trace(path: &str) -> Vec<[f64; 6]> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().expect("header").split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let names = ["crank.piston_e_top", "crank.piston_e_bot", "crank.piston_de_top", "crank.piston_de_bot", "crank.piston_v", "crank.piston_s"];
    let column = |n: &str| head.iter().position(|h| *h == n);
    let suffixes: Vec<&str> = if column(names[0]).is_some() { vec![""] } else { vec!["_1", "_2", "_3", "_4"] };
    let mut out = Vec::with_capacity(2 * rows.len() * suffixes.len());
    for suffix in suffixes {
        let cols = names.map(|n| column(&format!("{n}{suffix}")).unwrap_or_else(|| panic!("{path}: no column {n}{suffix}")));
        let piston: Vec<[f64; 6]> = rows.iter().map(|f| cols.map(|c| f[c].parse::<f64>().expect("number"))).collect();
        for w in piston.windows(2) {
            out.push(w[0]);
            out.push(std::array::from_fn(|k| 0.5 * (w[0][k] + w[1][k])));
        }
        out.extend(piston.last());
    }
    out
}

/// One pass of the master's per-step sequence over `xs`; returns a checksum
/// (sum of the bit patterns, wrapping) of every value read, and appends them to `dump` if given.
fn pass_dump(h: &mut Harness<PistonSkirtUnit>, xs: &[[f64; 6]], mut dump: Option<&mut Vec<f64>>) -> u64 {
    let forces = [F_TT, F_TA, F_BT, F_BA];
    let knowns = [E_TOP, E_BOT, DE_TOP, DE_BOT];
    let outputs: Vec<_> = piston_skirt::output_values(&Default::default()).map(|(vr, _)| vr).to_vec();
    let mut sum = 0u64;
    for x in xs {
        for (vr, v) in INPUTS.iter().zip(x) {
            h.store.set_real(*vr, *v);
        }
        h.unit.compute_outputs(0.0, &mut h.store, &mut h.ctx).unwrap();
        for vr in &outputs {
            sum = sum.wrapping_add(h.store.real(*vr).to_bits());
            if let Some(d) = dump.as_mut() {
                d.push(h.store.real(*vr));
            }
        }
        let mut col = [0.0; 4];
        for k in knowns {
            h.unit.directional_derivative(0.0, &mut h.store, &forces, &[k], &[1.0], &mut col, &mut h.ctx).unwrap();
            for v in col {
                sum = sum.wrapping_add(v.to_bits());
                if let Some(d) = dump.as_mut() {
                    d.push(v);
                }
            }
        }
    }
    sum
}

/// [`pass_dump`] without the dump.
fn pass(h: &mut Harness<PistonSkirtUnit>, xs: &[[f64; 6]]) -> u64 {
    pass_dump(h, xs, None)
}

/// `passes` timed passes over `xs`: seconds per step of each, and the checksum.
#[inline(never)]
fn timed(h: &mut Harness<PistonSkirtUnit>, xs: &[[f64; 6]], passes: usize) -> (Vec<f64>, u64) {
    let mut check = 0;
    let t = (0..passes)
        .map(|_| {
            let t0 = Instant::now();
            check = pass(h, black_box(xs));
            t0.elapsed().as_secs_f64() / xs.len() as f64
        })
        .collect();
    (t, check)
}

fn main() {
    let path = std::env::args().nth(1).expect("usage: skirt_cost <results.csv of an E6 or inline-4 run> [passes] [dump file]");
    let passes: usize = std::env::args().nth(2).map_or(7, |s| s.parse().expect("passes"));
    let xs = trace(&path);
    let mut h = Harness::<PistonSkirtUnit>::new(|_| {}).unwrap();
    if let Some(out) = std::env::args().nth(3) {
        // `cost <csv> <passes> <file>`: also write every value read (18 outputs, then
        // the 4 x 4 directional derivatives, per step) as little-endian f64 to <file>.
        let mut d = Vec::new();
        pass_dump(&mut h, &xs, Some(&mut d));
        std::fs::write(&out, d.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()).expect("write the dump");
    }
    let t0 = Instant::now();
    let check = pass(&mut h, &xs[..1]);
    black_box(check);
    println!("first step (builds the Greenwood-Tripp and rupture tables): {:.1} ms", t0.elapsed().as_secs_f64() * 1e3);
    let (mut t, check) = timed(&mut h, &xs, passes);
    t.sort_by(f64::total_cmp);
    println!("{} steps: median {:.2} us per step (outputs + 4 directional derivatives); checksum {check:016x}", xs.len(), t[t.len() / 2] * 1e6);
}
