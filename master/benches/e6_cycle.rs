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
//! First, and alone with `-- shipped`: the shipped coupled scenario and its
//! finite-width bearing swap (`e6_1800rpm_coupled_fd.toml`) exactly as a user
//! runs them (adaptive settling included), 5 runs each, alternating: the
//! median wall time per simulated engine cycle (`wall_time_s` over the
//! simulated time in cycles of 66.7 ms), each unit's median call time per FMI
//! function per macro step attempt and the master's (wall time minus the
//! units'); then the coupled answers against the explicit scenario at rtol
//! 1e-5 (peak bearing loads, eccentricities, smallest films) and the
//! finite-width bearing's 72 x 16 grid against 144 x 32.
//!
//! With `-- i4` only: the shipped inline-4 (`i4_1800rpm.toml`, crankshaft torsion
//! included) with `threads = 1` and with `threads = 2`, and the shipped coupled E6,
//! 5 runs each, alternating, as above: wall time per engine cycle of each, the
//! two threads' against one's and the inline-4's cost against the E6's.
//!
//! Run: `cargo bench -p cosim --bench e6_cycle` (exports the FMUs into
//! `target/bench-fmus` first; on a shared machine pin it to two cores, e.g.
//! `taskset -c 0,1`: one core would serialise the `threads = 2` runs).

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
    let units: Vec<String> = ["combustion", "crank_train", "crank_train_inline", "journal_bearing", "journal_bearing_fd", "piston_skirt", "ring_pack"].iter().map(|s| s.to_string()).collect();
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
    /// Output times and `crank.mb2_y` at them.
    t: Vec<f64>,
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
    let sys = match scenario.map_err(|e| e.to_string()).and_then(|s| System::build(s).map_err(|e| e.to_string())) {
        Ok(sys) => sys,
        Err(e) => {
            eprintln!("{label}: not run: {e}");
            return None;
        }
    };
    let report = run(&sys, RunOptions::new(dir.path())).ok()?;
    let s = &report.summary;
    if s["status"] != "completed" {
        eprintln!("{label}: {}", s["status"]);
        return None;
    }
    let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let col = lines.next().unwrap().split(',').position(|c| c == "crank.mb2_y").unwrap();
    let (mut t, mut mb2_y) = (Vec::new(), Vec::new());
    for l in lines {
        let mut f = l.split(',');
        t.push(f.next().unwrap().parse().unwrap());
        mb2_y.push(f.nth(col - 1).unwrap().parse().unwrap());
    }
    Some(Run {
        label: label.to_string(),
        steps: s["macro_steps"].as_f64().unwrap_or(0.0),
        rejected: s["rejected_steps"].as_f64().unwrap_or(0.0),
        wall: report.outcome.wall_time_s,
        t,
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

/// One run of a shipped scenario as a user runs it (settling included), its FMU
/// paths pointed at `fmus`, its text edited by `edit`, `sets` applied as
/// `cosim run --set` would.
fn shipped_run(file: &str, fmus: &Path, edit: &dyn Fn(String) -> String, sets: &[(&str, &str)]) -> serde_json::Value {
    let src = workspace().join("scenarios").join(file);
    let text = edit(std::fs::read_to_string(&src).unwrap().replace("\"../dist/", &format!("\"{}/", fmus.display())));
    let path = workspace().join("scenarios").join(format!(".bench_shipped_{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let scenario = Scenario::load(&path);
    let _ = std::fs::remove_file(&path);
    let mut scenario = scenario.expect("the shipped scenario loads");
    for (k, v) in sets {
        scenario.apply_set(&format!("{k}={v}")).expect("a valid --set");
    }
    let dir = tempfile::tempdir().unwrap();
    let sys = System::build(scenario).expect("build");
    let report = run(&sys, RunOptions::new(dir.path())).expect("run");
    assert_eq!(report.summary["status"], "completed", "{file}");
    // the engine figures `cosim run` adds to summary.json (after the run: not in its wall time)
    let opts = engine_report::ReportOptions { plots: false, ..engine_report::ReportOptions::default() };
    let metrics = engine_report::engine_report(dir.path(), &opts).expect("engine report");
    let mut summary = report.summary;
    summary["engine"] = serde_json::to_value(&metrics).unwrap();
    summary
}

/// Engine cycles a run simulated (settling included; 1800 rpm cycles of 66.7 ms).
fn cycles_of(s: &serde_json::Value) -> f64 {
    let cycle = 4.0 * std::f64::consts::PI / 188.49555921538757;
    (s["stop_time"].as_f64().unwrap() - s["start_time"].as_f64().unwrap()) / cycle
}

/// The worst relative deviation of `run`'s engine figures from `reference`'s:
/// peak bearing loads, largest eccentricity ratios, and smallest films (of the
/// conjunctions whose name starts with `films_of`).
fn deviations(run: &serde_json::Value, reference: &serde_json::Value, films_of: &str) -> [(f64, String); 3] {
    let (e, r) = (&run["engine"], &reference["engine"]);
    let rel = |a: &serde_json::Value, b: &serde_json::Value| match (a.as_f64(), b.as_f64()) {
        (Some(a), Some(b)) => (a / b - 1.0).abs(),
        _ => f64::NAN,
    };
    let find = |list: &serde_json::Value, key: &str, name: &serde_json::Value| list.as_array().unwrap().iter().find(|x| x[key] == *name).cloned().unwrap_or_default();
    let mut worst = [(0.0, String::new()), (0.0, String::new()), (0.0, String::new())];
    let mut keep = |k: usize, d: f64, what: String| {
        if d >= worst[k].0 || d.is_nan() {
            worst[k] = (d, what);
        }
    };
    for b in e["bearings"].as_array().unwrap() {
        let rb = find(&r["bearings"], "instance", &b["instance"]);
        keep(0, rel(&b["peak_load_n"]["value"], &rb["peak_load_n"]["value"]), b["instance"].to_string());
        keep(1, rel(&b["eccentricity_ratio"]["max"], &rb["eccentricity_ratio"]["max"]), b["instance"].to_string());
    }
    for m in e["min_films"].as_array().unwrap().iter().filter(|m| m["conjunction"].as_str().unwrap_or("").starts_with(films_of)) {
        let rm = find(&r["min_films"], "column", &m["column"]);
        keep(2, rel(&m["h_min_m"], &rm["h_min_m"]), m["conjunction"].to_string());
    }
    worst
}

/// Median wall time per cycle of `runs` (summaries) and each unit's median call
/// time per FMI function per macro step attempt, with the master's share (wall
/// time minus the units'), as the README's table prints them.
fn per_step_table(label: &str, runs: &[serde_json::Value]) -> f64 {
    let s0 = &runs[0];
    let attempts = s0["macro_steps"].as_f64().unwrap() + s0["rejected_steps"].as_f64().unwrap();
    let per_cycle = median(runs.iter().map(|s| s["wall_time_s"].as_f64().unwrap() / cycles_of(s)).collect());
    println!(
        "{label}: {:.2} cycles simulated (settling included), {} macro steps + {} rejected ({:.0} attempts per cycle), median of {} runs:",
        cycles_of(s0),
        s0["macro_steps"],
        s0["rejected_steps"],
        attempts / cycles_of(s0),
        runs.len()
    );
    println!("  wall time per engine cycle: {:.1} ms ({:.2} x real time)", per_cycle * 1e3, per_cycle / (4.0 * std::f64::consts::PI / 188.49555921538757));
    println!("  | per macro step attempt [us] | total | fmi2DoStep | fmi2GetReal | fmi2GetDirectionalDerivative | state save/restore | other |");
    println!("  |---|---|---|---|---|---|---|");
    let names: Vec<String> = s0["instances"].as_object().unwrap().keys().cloned().collect();
    let mut units_total = Vec::new();
    for s in runs {
        units_total.push(s["instances"].as_object().unwrap().values().map(|u| u["call_time_s"].as_f64().unwrap()).sum::<f64>());
    }
    for name in &names {
        let f = |pick: &dyn Fn(&str) -> bool| {
            median(
                runs.iter()
                    .map(|s| {
                        let by = s["instances"][name]["call_time_by_function_s"].as_object().unwrap();
                        by.iter().filter(|(k, _)| pick(k)).map(|(_, v)| v.as_f64().unwrap()).sum::<f64>().max(0.0) / attempts * 1e6 + 0.0
                    })
                    .collect(),
            )
        };
        let state = |k: &str| k.ends_with("FMUstate");
        let named = ["fmi2DoStep", "fmi2GetReal", "fmi2GetDirectionalDerivative"];
        println!(
            "  | {name} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |",
            f(&|_| true),
            f(&|k| k == "fmi2DoStep"),
            f(&|k| k == "fmi2GetReal"),
            f(&|k| k == "fmi2GetDirectionalDerivative"),
            f(&state),
            f(&|k| !state(k) && !named.contains(&k))
        );
    }
    let units = median(units_total.iter().map(|u| u / attempts * 1e6).collect());
    let wall = median(runs.iter().map(|s| s["wall_time_s"].as_f64().unwrap() / attempts * 1e6).collect());
    println!("  | all units | {units:.1} | | | | | |");
    println!("  | master (wall time minus the units) | {:.1} | | | | | |", wall - units);
    println!("  | **wall time** | {wall:.1} | | | | | |");
    per_cycle
}

/// The shipped coupled scenario and its finite-width bearing swap as a user
/// runs them (settling included), `n` runs each, alternating; their answers
/// against the explicit scenario at rtol 1e-5 and the finite-width bearing's
/// against a grid twice as fine each way.
fn shipped(fmus: &Path, n: usize) {
    let (mut short, mut fd) = (Vec::new(), Vec::new());
    for _ in 0..n {
        short.push(shipped_run("e6_1800rpm_coupled.toml", fmus, &|t| t, &[]));
        fd.push(shipped_run("e6_1800rpm_coupled_fd.toml", fmus, &|t| t, &[]));
    }
    let a = per_step_table("shipped e6_1800rpm_coupled.toml", &short);
    let b = per_step_table("shipped e6_1800rpm_coupled_fd.toml (finite-width main bearings)", &fd);
    println!("finite-width swap / short bearings, wall time per cycle: {:.2}x", b / a);
    let reference = shipped_run("e6_1800rpm.toml", fmus, &|t| t.replacen("rtol = 1e-4", "rtol = 1e-5", 1), &[]);
    let what = ["peak bearing load", "largest eccentricity ratio", "smallest film"];
    for (k, (d, at)) in deviations(&short[0], &reference, "").iter().enumerate() {
        println!("coupled vs explicit rtol 1e-5: {} within {d:.1e} (worst: {at})", what[k]);
    }
    let fine = shipped_run(
        "e6_1800rpm_coupled_fd.toml",
        fmus,
        &|t| t,
        &[("bearing_front.n_theta", "144"), ("bearing_front.n_z", "32"), ("bearing_rear.n_theta", "144"), ("bearing_rear.n_z", "32")],
    );
    for (k, (d, at)) in deviations(&fd[0], &fine, "bearing").iter().enumerate() {
        println!("finite-width 72 x 16 vs 144 x 32 grid: {} within {d:.1e} (worst: {at}; films of the bearings only)", what[k]);
    }
}

/// Scenario `text` with `[algorithm] threads = n` (its own `threads` line replaced).
fn with_threads(text: String, n: usize) -> String {
    let kept: Vec<&str> = text.lines().filter(|l| !l.trim_start().starts_with("threads")).collect();
    kept.join("\n").replacen("[algorithm]\n", &format!("[algorithm]\nthreads = {n}\n"), 1)
}

/// The shipped inline-4 on one and on two threads (the worker pool) against
/// the shipped coupled E6, `n` runs each, alternating.
fn inline_four(fmus: &Path, n: usize) {
    let (mut serial, mut two, mut e6) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..n {
        serial.push(shipped_run("i4_1800rpm.toml", fmus, &|t| with_threads(t, 1), &[]));
        two.push(shipped_run("i4_1800rpm.toml", fmus, &|t| with_threads(t, 2), &[]));
        e6.push(shipped_run("e6_1800rpm_coupled.toml", fmus, &|t| t, &[]));
    }
    let a = per_step_table("shipped i4_1800rpm.toml, threads = 1", &serial);
    let a2 = per_step_table("shipped i4_1800rpm.toml, threads = 2 (the units' times overlap: the master's row is wall time minus their sum)", &two);
    let b = per_step_table("shipped e6_1800rpm_coupled.toml", &e6);
    println!("inline-4 threads = 2 / threads = 1, wall time per cycle: {:.3}x", a2 / a);
    println!("inline-4 / coupled E6, wall time per cycle: {:.2}x (threads = 1), {:.2}x (threads = 2)", a / b, a2 / b);
}

fn main() {
    let fmus = export();
    if std::env::args().any(|a| a == "i4") {
        inline_four(&fmus, 5);
        return;
    }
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
        // Fixed steps of the explicit scenario (the unit cost a user of another master sees).
        for h in ["2e-6", "1e-6"].into_iter().filter(|_| file == "e6_1800rpm.toml") {
            let label = format!("{file} fixed {h} s");
            // Fixed step: no rtol line (absent = fixed step, contract).
            let edit = move |t: String| {
                t.lines()
                    // and the keys that only error control takes (the scenario refuses them without rtol)
                    .filter(|l| !["rtol", "atol", "on_jump", "safety", "max_growth", "max_shrink", "jump_resolution"].iter().any(|k| l.starts_with(k)))
                    .map(|l| if l.starts_with("step =") { format!("step = {h}") } else { l.to_string() })
                    .collect::<Vec<_>>()
                    .join("\n")
            };
            if let Some(r) = one_cycle(file, &fmus, &label, &edit) {
                runs.push(r);
            }
        }
    }
    let (ref_t, reference) = runs.iter().find(|r| r.label == "e6_1800rpm.toml rtol 1e-5").map(|r| (r.t.clone(), r.mb2_y.clone())).unwrap_or_default();
    let range = reference.iter().cloned().fold(f64::MIN, f64::max) - reference.iter().cloned().fold(f64::MAX, f64::min);
    // the reference at time t, linear between its output points (the runs' grids differ)
    let at = |t: f64| -> Option<f64> {
        let k = ref_t.windows(2).position(|w| w[0] <= t && t <= w[1])?;
        let (t0, t1) = (ref_t[k], ref_t[k + 1]);
        Some(reference[k] + if t1 > t0 { (t - t0) / (t1 - t0) * (reference[k + 1] - reference[k]) } else { 0.0 })
    };
    println!("| run | macro steps per cycle | rejected | wall time per cycle [s] | x real time | max dev. of mb2_y / range |");
    println!("|---|---|---|---|---|---|");
    for r in &runs {
        let dev = r.t.iter().zip(&r.mb2_y).filter_map(|(&t, &y)| Some((y - at(t)?).abs())).fold(0.0, f64::max) / range.max(1e-300);
        println!("| {} | {:.0} | {:.0} | {:.3} | {:.2} | {:.2e} |", r.label, r.steps, r.rejected, r.wall, r.wall / (4.0 * std::f64::consts::PI / 188.49555921538757), dev);
    }
}
