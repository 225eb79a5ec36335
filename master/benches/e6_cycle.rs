//! Wall time per simulated E6 engine cycle (a bench binary, not a test).
//!
//! Runs one 1800 rpm cycle (720 deg, 66.7 ms) of `scenarios/e6_1800rpm.toml`
//! (and of `scenarios/e6_1800rpm_coupled.toml`, the interface-Jacobian
//! coupling, when it exists) at rtol 1e-3, 1e-4 and 1e-5, and at fixed
//! macro steps; the coupled scenario also without its `[[coupling]]` tables
//! (explicit coupling with the same tolerances, extrapolation 1 and 2); reports macro steps, rejected steps, wall time per cycle
//! against the real-time budget (66.7 ms per cycle), and the accuracy of
//! each run: the largest deviation of the rear journal position `crank.mb2_y`
//! from the rtol 1e-5 run on the 1e-4 s output grid, relative to its range.
//!
//! First, and alone with `-- shipped`: the shipped coupled scenario exactly
//! as a user runs it (adaptive settling included), 5 runs: the median wall
//! time per simulated engine cycle (`wall_time_s` over the simulated time in
//! cycles of 66.7 ms) and each unit's median call time per macro step.
//!
//! Run: `cargo bench -p cosim --bench e6_cycle` (exports the FMUs into
//! `target/bench-fmus` first; pin it, e.g. `taskset -c 1`, on a shared machine).

use cosim::run::{run, RunOptions};
use cosim::scenario::Scenario;
use cosim::system::System;
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn export() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| workspace().join("target"));
    let out = target.join("bench-fmus");
    let units: Vec<String> = ["combustion", "crank_train", "journal_bearing", "piston_skirt", "ring_pack"].iter().map(|s| s.to_string()).collect();
    let opts = fmu_export::pack::PackOptions { workspace: workspace(), out_dir: out.clone(), target_dir: Some(target), release: true, fmi: fmu_export::pack::FmiVersion::Fmi2 };
    fmu_export::pack::pack(&units, &opts).expect("export the E6 FMUs");
    // extract the archives under the build directory, not into the user's ~/.cache/cosim
    if std::env::var_os("COSIM_CACHE_DIR").is_none() {
        std::env::set_var("COSIM_CACHE_DIR", out.join("cache"));
    }
    out
}

struct Run {
    label: String,
    steps: f64,
    rejected: f64,
    wall: f64,
    mb2_y: Vec<f64>,
}

fn one_cycle(file: &str, fmus: &Path, label: &str, edit: &dyn Fn(String) -> String) -> Option<Run> {
    let src = workspace().join("scenarios").join(file);
    let text = std::fs::read_to_string(&src).ok()?;
    // One cycle from the start state: no settling (the adaptive-settling keys dropped).
    let settle_keys = ["settle_tolerance", "settle_signals", "settle_energy =", "settle_energy_tolerance", "max_settle_cycles"];
    let text = text
        .lines()
        .filter(|l| !settle_keys.iter().any(|k| l.starts_with(k)))
        .collect::<Vec<_>>()
        .join("\n")
        .replace("\"../dist/", &format!("\"{}/", fmus.display()))
        .replace("settle_cycles = 1", "settle_cycles = 0")
        .replace("cycles = 2 ", "cycles = 1 ");
    let dir = tempfile::tempdir().unwrap();
    let path = workspace().join("scenarios").join(format!(".bench_{}.toml", std::process::id()));
    std::fs::write(&path, edit(text)).unwrap();
    let scenario = Scenario::load(&path);
    let _ = std::fs::remove_file(&path);
    let sys = System::build(scenario.ok()?).ok()?;
    let report = run(&sys, RunOptions::new(dir.path())).ok()?;
    let s = &report.summary;
    if s["status"] != "completed" {
        eprintln!("{label}: {}", s["status"]);
        return None;
    }
    let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let col = lines.next().unwrap().split(',').position(|c| c == "crank.mb2_y").unwrap();
    let mb2_y = lines.map(|l| l.split(',').nth(col).unwrap().parse().unwrap()).collect();
    Some(Run {
        label: label.to_string(),
        steps: s["macro_steps"].as_f64().unwrap_or(0.0),
        rejected: s["rejected_steps"].as_f64().unwrap_or(0.0),
        wall: report.outcome.wall_time_s,
        mb2_y,
    })
}

/// The coupled scenario without its `[[coupling]]` tables: explicit coupling
/// with exactly the coupled run's tolerances (`atol_for`), extrapolation order `p`.
fn uncoupled(text: String, p: u8) -> String {
    let cut = text.find("\n[[coupling]]").unwrap_or(text.len());
    text[..cut].replace("extrapolation = 2", &format!("extrapolation = {p}"))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The shipped coupled scenario as a user runs it (settling included), `n` runs.
fn shipped(fmus: &Path, n: usize) {
    let src = workspace().join("scenarios").join("e6_1800rpm_coupled.toml");
    let text = std::fs::read_to_string(&src).unwrap().replace("\"../dist/", &format!("\"{}/", fmus.display()));
    let path = workspace().join("scenarios").join(format!(".bench_shipped_{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let scenario = Scenario::load(&path);
    let _ = std::fs::remove_file(&path);
    let scenario = scenario.expect("the shipped scenario loads");
    let cycle = 4.0 * std::f64::consts::PI / 188.49555921538757;
    let (mut per_cycle, mut units, mut steps, mut cycles) = (Vec::new(), std::collections::BTreeMap::<String, Vec<f64>>::new(), 0.0, 0.0);
    for _ in 0..n {
        let dir = tempfile::tempdir().unwrap();
        let sys = System::build(scenario.clone()).expect("build");
        let report = run(&sys, RunOptions::new(dir.path())).expect("run");
        let s = &report.summary;
        assert_eq!(s["status"], "completed");
        cycles = (s["stop_time"].as_f64().unwrap() - s["start_time"].as_f64().unwrap()) / cycle;
        steps = s["macro_steps"].as_f64().unwrap() + s["rejected_steps"].as_f64().unwrap();
        per_cycle.push(report.outcome.wall_time_s / cycles);
        for (name, u) in s["instances"].as_object().unwrap() {
            let calls = u["calls"]["fmi2DoStep"].as_f64().unwrap_or(1.0);
            units.entry(name.clone()).or_default().push(u["call_time_s"].as_f64().unwrap() / calls * 1e6);
        }
    }
    println!("shipped e6_1800rpm_coupled.toml: {cycles:.2} cycles simulated (settling included), {steps:.0} macro steps incl. rejected, median of {n} runs:");
    println!("  wall time per engine cycle: {:.1} ms ({:.2} x real time)", median(per_cycle.clone()) * 1e3, median(per_cycle) / cycle);
    for (name, v) in units {
        println!("  {name}: {:.1} us per macro step", median(v));
    }
}

fn main() {
    let fmus = export();
    shipped(&fmus, 5);
    if std::env::args().any(|a| a == "shipped") {
        return;
    }
    let mut runs = Vec::new();
    for file in ["e6_1800rpm.toml", "e6_1800rpm_coupled.toml"] {
        if !workspace().join("scenarios").join(file).exists() {
            continue;
        }
        for rtol in ["1e-3", "1e-4", "1e-5"] {
            let label = format!("{file} rtol {rtol}");
            let edit = move |t: String| t.replacen("rtol = 1e-4", &format!("rtol = {rtol}"), 1);
            if let Some(r) = one_cycle(file, &fmus, &label, &edit) {
                runs.push(r);
            }
            if file == "e6_1800rpm_coupled.toml" {
                // The fair baseline: explicit coupling at the same rtol and atol_for.
                for p in [1u8, 2] {
                    let label = format!("{file} without [[coupling]], extrapolation {p}, rtol {rtol}");
                    let edit = move |t: String| uncoupled(t.replacen("rtol = 1e-4", &format!("rtol = {rtol}"), 1), p);
                    if let Some(r) = one_cycle(file, &fmus, &label, &edit) {
                        runs.push(r);
                    }
                }
            }
        }
        for h in ["2e-6", "1e-6"] {
            let label = format!("{file} fixed {h} s");
            // Fixed step: no rtol line (absent = fixed step, contract).
            let edit = move |t: String| {
                t.lines()
                    .filter(|l| !l.starts_with("rtol") && !l.starts_with("atol"))
                    .map(|l| if l.starts_with("step =") { format!("step = {h}") } else { l.to_string() })
                    .collect::<Vec<_>>()
                    .join("\n")
            };
            if let Some(r) = one_cycle(file, &fmus, &label, &edit) {
                runs.push(r);
            }
        }
    }
    let reference = runs.iter().find(|r| r.label == "e6_1800rpm.toml rtol 1e-5").map(|r| r.mb2_y.clone()).unwrap_or_default();
    let range = reference.iter().cloned().fold(f64::MIN, f64::max) - reference.iter().cloned().fold(f64::MAX, f64::min);
    println!("| run | macro steps per cycle | rejected | wall time per cycle [s] | x real time | max dev. of mb2_y / range |");
    println!("|---|---|---|---|---|---|");
    for r in &runs {
        let n = r.mb2_y.len().min(reference.len());
        let dev = (0..n).map(|k| (r.mb2_y[k] - reference[k]).abs()).fold(0.0, f64::max) / range.max(1e-300);
        println!("| {} | {:.0} | {:.0} | {:.3} | {:.2} | {:.2e} |", r.label, r.steps, r.rejected, r.wall, r.wall / (4.0 * std::f64::consts::PI / 188.49555921538757), dev);
    }
}
