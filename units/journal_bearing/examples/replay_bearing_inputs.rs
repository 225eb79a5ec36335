//! Replays recorded main-bearing inputs through the `journal_bearing` unit,
//! the calls the master makes at each attempt of the shipped inline-4
//! (`scenarios/i4_1800rpm.toml`), in its order: the outputs recomputed after
//! the propagation set the inputs (`compute_outputs`, what `fmi2GetReal` runs
//! when inputs changed), the four `fmi2GetDirectionalDerivative` calls of the
//! interface Jacobian at the same inputs (unit seeds on `x, y, vx, vy`,
//! unknowns `fx, fy`) and the step (`do_step` with first input derivatives);
//! `dump` also rejects every fifth attempt (state save and restore by
//! `clone_from`, as the FMU-state functions do) and asks for `torque` along
//! `omega` (the finite-difference path).
//!
//! What it is for: the bit-for-bit proof that a speed-up changes nothing
//! (`dump`: every output and derivative of every call as its bit pattern,
//! compare the files of the old and the new code with `cmp`), and the cost per
//! call under callgrind (`bench`: the calls in functions of their own, never
//! inlined, so `callgrind_annotate --inclusive=yes` gives their instructions).
//! It must never be used as a test of the physics: it checks nothing itself.
//!
//! Inputs: `results.csv` of a run of the inline-4 (`cosim run
//! scenarios/i4_1800rpm.toml --out DIR`), its columns `crank.mb<j>_x, _y, _vx,
//! _vy` (j = 1..5) and `crank.omega`; every row, every bearing.
//!
//!     cargo run --release -p journal_bearing --example replay_bearing_inputs -- dump DIR/results.csv out.txt
//!     cargo run --release -p journal_bearing --example replay_bearing_inputs -- bench DIR/results.csv

use fmu_export::{Ctx, Store, Unit, Vr};
use journal_bearing::*;
use std::hint::black_box;

/// One bearing's inputs at one recorded time: `[x, y, vx, vy, omega]`, and
/// their rate to the next row (first input derivatives for the step).
struct Sample {
    u: [f64; 5],
    du_dt: [f64; 5],
    h: f64,
}

fn read_samples(path: &str) -> Result<Vec<Sample>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or_else(|| format!("{path}: empty"))?.split(',').map(|s| s.trim().trim_matches('"')).collect();
    let col = |name: &str| header.iter().position(|h| *h == name).ok_or_else(|| format!("{path}: no column `{name}`"));
    let time = col("time")?;
    let omega = col("crank.omega")?;
    let mut cols = Vec::new();
    for j in 1..=5 {
        let c: Result<Vec<usize>, String> = ["x", "y", "vx", "vy"].iter().map(|v| col(&format!("crank.mb{j}_{v}"))).collect();
        cols.push(c?);
    }
    let rows: Vec<Vec<f64>> = lines
        .enumerate()
        .map(|(i, l)| l.split(',').map(|s| s.trim().parse::<f64>().map_err(|e| format!("{path}: row {}: {e}", i + 2))).collect())
        .collect::<Result<_, _>>()?;
    let mut samples = Vec::new();
    for w in rows.windows(2) {
        let h = w[1][time] - w[0][time];
        if !(h > 0.0) {
            continue;
        }
        for c in &cols {
            let at = |r: &Vec<f64>| [r[c[0]], r[c[1]], r[c[2]], r[c[3]], r[omega]];
            let (u0, u1) = (at(&w[0]), at(&w[1]));
            samples.push(Sample { u: u0, du_dt: std::array::from_fn(|i| (u1[i] - u0[i]) / h), h });
        }
    }
    Ok(samples)
}

const KIN: [Vr; 5] = [X, Y, VX, VY, OMEGA];

fn set_inputs(store: &mut Store, s: &Sample, with_derivatives: bool) {
    for (i, &vr) in KIN.iter().enumerate() {
        store.set_real(vr, s.u[i]);
        if with_derivatives {
            store.set_input_derivative(vr, 1, s.du_dt[i]);
        }
    }
}

/// The interface Jacobian's four calls, as the master makes them.
#[inline(never)]
fn four_directional_derivatives(unit: &mut JournalBearingUnit, store: &mut Store, ctx: &mut Ctx, jac: &mut [[f64; 2]; 4]) {
    for (k, col) in jac.iter_mut().enumerate() {
        let mut seed = [0.0; 4];
        seed[k] = 1.0;
        unit.directional_derivative(0.0, store, &[FX, FY], &[X, Y, VX, VY], &seed, col, ctx).expect("directional derivative");
    }
}

/// The outputs after inputs were set (`fmi2GetReal` on stale outputs).
#[inline(never)]
fn get_outputs(unit: &mut JournalBearingUnit, store: &mut Store, ctx: &mut Ctx) {
    unit.compute_outputs(0.0, store, ctx).expect("compute_outputs");
}

/// One step with the input derivatives set.
#[inline(never)]
fn step(unit: &mut JournalBearingUnit, store: &mut Store, ctx: &mut Ctx, h: f64) {
    unit.do_step(0.0, h, store, ctx).expect("do_step");
    store.clear_input_derivatives();
}

/// A directional derivative of an output the Jacobian does not cover (the
/// finite-difference path): `torque` along `omega`, with `fx`.
#[inline(never)]
fn torque_derivative(unit: &mut JournalBearingUnit, store: &mut Store, ctx: &mut Ctx, out: &mut [f64; 2]) {
    unit.directional_derivative(0.0, store, &[FX, TORQUE], &[OMEGA], &[1.0], out, ctx).expect("directional derivative");
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: replay_bearing_inputs dump RESULTS.csv OUT.txt | bench RESULTS.csv [REPEATS]";
    let (mode, csv) = (args.get(1).ok_or(usage)?, args.get(2).ok_or(usage)?);
    let samples = read_samples(csv)?;
    let mut store = Store::from_spec(&JournalBearingUnit::spec());
    let mut ctx = Ctx::new("replay");
    let mut unit = JournalBearingUnit::new(&store, &mut ctx).map_err(|e| e.to_string())?;
    let outputs: Vec<Vr> = output_values(&physics::BearingOutputs::default()).iter().map(|(vr, _)| *vr).collect();
    match mode.as_str() {
        "dump" => {
            let path = args.get(3).ok_or(usage)?;
            let mut text = String::new();
            let mut line = |xs: &mut dyn Iterator<Item = f64>| {
                let words: Vec<String> = xs.map(|x| format!("{:016x}", x.to_bits())).collect();
                text.push_str(&words.join(" "));
                text.push('\n');
            };
            let (mut saved_unit, mut saved_store) = (unit.clone(), store.clone());
            for (n, s) in samples.iter().enumerate() {
                // As at a communication point and the next attempt: the outputs
                // at the new inputs (propagation), the state saved, the
                // Jacobian at the same inputs, the step to the inputs
                // extrapolated to h; every fifth attempt rejected (the state
                // restored) and tried again with h / 2.
                set_inputs(&mut store, s, false);
                get_outputs(&mut unit, &mut store, &mut ctx);
                line(&mut outputs.iter().map(|&vr| store.real(vr)));
                saved_unit.clone_from(&unit);
                saved_store.clone_from(&store);
                let tries: &[f64] = if n % 5 == 0 { &[1.0, 0.5] } else { &[1.0] };
                for (i, &f) in tries.iter().enumerate() {
                    if i > 0 {
                        unit.clone_from(&saved_unit);
                        store.clone_from(&saved_store);
                    }
                    let mut jac = [[0.0; 2]; 4];
                    four_directional_derivatives(&mut unit, &mut store, &mut ctx, &mut jac);
                    line(&mut jac.iter().flatten().copied());
                    let mut fd = [0.0; 2];
                    torque_derivative(&mut unit, &mut store, &mut ctx, &mut fd);
                    line(&mut fd.iter().copied());
                    set_inputs(&mut store, s, true);
                    step(&mut unit, &mut store, &mut ctx, f * s.h);
                    line(&mut outputs.iter().map(|&vr| store.real(vr)));
                }
            }
            std::fs::write(path, text).map_err(|e| format!("{path}: {e}"))?;
            println!("{} samples (rows x 5 bearings) dumped to {path}", samples.len());
        }
        "bench" => {
            let repeats: usize = args.get(3).map(|r| r.parse().map_err(|e| format!("REPEATS: {e}"))).transpose()?.unwrap_or(1);
            let mut jac = [[0.0; 2]; 4];
            for _ in 0..repeats {
                for s in &samples {
                    set_inputs(&mut store, s, false);
                    get_outputs(&mut unit, &mut store, &mut ctx);
                    four_directional_derivatives(&mut unit, &mut store, &mut ctx, &mut jac);
                    set_inputs(&mut store, s, true);
                    step(&mut unit, &mut store, &mut ctx, s.h);
                    black_box(&jac);
                }
            }
            println!("{} samples x {repeats}: four_directional_derivatives, get_outputs and step called {} times each", samples.len(), samples.len() * repeats);
        }
        _ => return Err(usage.into()),
    }
    Ok(())
}
