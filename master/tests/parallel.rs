//! The worker pool of `[algorithm] threads > 1` (master/src/algorithm/parallel.rs):
//! the shipped engine scenarios give the serial run's `results.csv` byte for
//! byte on two threads (and the same steps, rejections and FMI calls per unit);
//! a unit's error, discard or stop request gives the serial run's outcome; the
//! units really run at once, and each unit's call times stay its own.
//!
//! The reference of every comparison is the same scenario run with
//! `threads = 1`, the serial code path; the timing test's is `test_faulty`'s
//! `step_delay` (each `fmi2DoStep` sleeps that long).

mod common;

use common::*;
use cosim::run::{run as run_to, RunOptions};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The engine FMUs (exported once per test binary).
fn engine_fmus() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        export(
            "cosim-test-engine-fmus",
            &["combustion", "crank_train", "crank_train_inline", "journal_bearing", "piston_skirt", "ring_pack"],
        )
    })
}

/// Scenario `text` with `threads` (any `threads =` line it has replaced).
fn with_threads(text: &str, threads: usize) -> String {
    let kept: Vec<&str> = text.lines().filter(|l| !l.trim_start().starts_with("threads")).collect();
    kept.join("\n").replacen("[algorithm]\n", &format!("[algorithm]\nthreads = {threads}\n"), 1)
}

/// Run the shipped scenario `file` with `threads` into a fresh folder:
/// `results.csv`'s bytes and `summary.json`.
fn shipped(file: &str, threads: usize) -> (Vec<u8>, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap().keep();
    let scenarios = workspace().join("scenarios");
    for table in ["i4_dyno_load.csv", "e6_dyno_load.csv"] {
        std::fs::copy(scenarios.join(table), dir.join(table)).unwrap();
    }
    let text = std::fs::read_to_string(scenarios.join(file)).unwrap();
    let text = with_threads(&text, threads).replace("\"../dist/", &format!("\"{}/", engine_fmus().display()));
    let sys = system(&dir, &text);
    assert_eq!(sys.scenario.algorithm.threads, threads);
    let out = dir.join("out");
    let report = run_to(&sys, RunOptions::new(&out)).unwrap_or_else(|e| panic!("{file}: {e}"));
    assert_eq!(report.exit_code(), 0, "{file} on {threads} threads: {:?}", report.outcome.status);
    (std::fs::read(out.join("results.csv")).unwrap(), summary(&out))
}

/// Per unit: its FMI calls by function (the counts, not the times).
fn calls(summary: &serde_json::Value) -> Vec<(String, serde_json::Value)> {
    summary["instances"].as_object().unwrap().iter().map(|(k, v)| (k.clone(), v["calls"].clone())).collect()
}

fn assert_identical_on_two_threads(file: &str) {
    let (serial, s1) = shipped(file, 1);
    let (parallel, s2) = shipped(file, 2);
    assert!(serial.len() > 1000, "{file}: results.csv has {} bytes", serial.len());
    if serial != parallel {
        let at = serial.iter().zip(&parallel).position(|(a, b)| a != b).unwrap_or(serial.len().min(parallel.len()));
        let line = serial[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        panic!("{file}: results.csv differs between threads = 1 and 2 from line {line} (byte {at})");
    }
    for key in ["macro_steps", "rejected_steps", "status", "settling", "limiting_signals"] {
        assert_eq!(s1[key], s2[key], "{file}: summary.json `{key}`");
    }
    assert_eq!(calls(&s1), calls(&s2), "{file}: FMI calls per unit");
}

#[test]
fn shipped_inline4_is_byte_identical_on_two_threads() {
    assert_identical_on_two_threads("i4_1800rpm.toml");
}

#[test]
fn shipped_inline4_big_end_and_damper_are_byte_identical_on_two_threads() {
    assert_identical_on_two_threads("i4_1800rpm_big_end.toml");
    assert_identical_on_two_threads("i4_1800rpm_damper.toml");
}

#[test]
fn coupled_e6_is_byte_identical_on_two_threads() {
    assert_identical_on_two_threads("e6_1800rpm_coupled.toml");
}

/// Four `test_faulty` units: `f2` and `f3` read `f1` (they share the
/// propagation's first level), `f4` reads `f3`'s direct-feedthrough output `z`
/// (the second level); `extra` parameters on `f3`; error control (rollback) on.
fn faulty_units(threads: usize, extra_f3: &str) -> String {
    let f = fmu("test_faulty");
    let unit = |name: &str, gain: f64, extra: &str| {
        format!("[[unit]]\nname = \"{name}\"\nfmu = \"{f}\"\n[unit.parameters]\ngain = {gain}\noffset = 0.5\n{extra}\n")
    };
    format!(
        "[simulation]\nstop_time = 1.0\n\n[algorithm]\nthreads = {threads}\nstep = 0.01\nmax_step = 0.05\nrtol = 1e-4\natol = 1e-6\n\n{}{}{}{}\
         [[connection]]\nfrom = \"f1.y\"\nto = \"f2.u\"\n[[connection]]\nfrom = \"f1.y\"\nto = \"f3.u\"\n\
         [[connection]]\nfrom = \"f3.z\"\nto = \"f4.u\"\n\n\
         [output]\nrecord = [\"*.y\", \"*.z\"]\n",
        unit("f1", 0.3, ""),
        unit("f2", -0.2, ""),
        unit("f3", 0.1, extra_f3),
        unit("f4", 0.4, ""),
    )
}

/// The outcome of [`faulty_units`] on `threads`: the status as the summary writes it, the
/// counters, and the recorded rows' bits.
fn faulty_outcome(threads: usize, extra_f3: &str) -> (String, u64, u64, Vec<Vec<u64>>) {
    let dir = tempfile::tempdir().unwrap();
    let sys = system(dir.path(), &faulty_units(threads, extra_f3));
    assert_eq!(sys.ordering.levels, vec![vec![1, 2], vec![3]]);
    let (outcome, rec) = run(&sys, None);
    let rows = rec.rows.iter().map(|r| r.iter().map(|x| x.to_bits()).collect()).collect();
    (format!("{:?}", outcome.status), outcome.macro_steps, outcome.rejected_steps, rows)
}

#[test]
fn a_units_error_discard_or_stop_is_the_serial_runs_on_two_threads() {
    for (extra, expect) in [
        // fmi2Error in f3's step past t = 0.5: the run fails naming f3.
        ("error_time = 0.5", "f3"),
        // f3 discards steps longer than 1 ms after t = 0.3: rejected and retried shorter.
        ("discard_time = 0.3\ndiscard_max_step = 1e-3", "Completed"),
        // f3 asks to stop at t = 0.4.
        ("terminate_time = 0.4", "f3"),
    ] {
        let serial = faulty_outcome(1, extra);
        let parallel = faulty_outcome(2, extra);
        assert!(serial.0.contains(expect), "{extra}: serial outcome {}", serial.0);
        assert!(!serial.3.is_empty(), "{extra}: nothing recorded");
        assert_eq!(serial, parallel, "{extra}: threads = 1 and 2 differ");
    }
    // The discard case did reject (so the rollback ran on the pool).
    assert!(faulty_outcome(2, "discard_time = 0.3\ndiscard_max_step = 1e-3").2 > 0);
}

/// Two `test_faulty` units whose fmi2DoStep meet at a rendezvous (each writes a file
/// for its step and waits up to 5 s for the other's) and then sleep 4 ms and 12 ms;
/// 20 fixed steps. On two threads every step of both meets its peer's: they ran at
/// the same time. Serially (the check that the rendezvous can fail) the first unit's
/// step waits for one that comes only after it returns, and misses each time. Each
/// unit's own fmi2DoStep time is at least 20 x its sleep (80 ms, 240 ms), whatever
/// thread ran it, and the fast unit is not billed the slow one's time.
#[test]
fn units_step_at_once_and_keep_their_own_call_times() {
    let f = fmu("test_faulty");
    let run = |threads: usize, steps: usize, wait: f64| {
        let dir = tempfile::tempdir().unwrap();
        let meet = dir.path().join("rendezvous");
        std::fs::create_dir(&meet).unwrap();
        let meet = meet.display().to_string();
        let text = format!(
            "[simulation]\nstop_time = {stop}\n\n[algorithm]\nthreads = {threads}\nstep = 0.01\n\n\
             [[unit]]\nname = \"fast\"\nfmu = \"{f}\"\n[unit.parameters]\nstep_delay = 0.004\n\
             rendezvous = \"{meet}\"\nrendezvous_self = \"fast\"\nrendezvous_peer = \"slow\"\nrendezvous_wait = {wait}\n\
             [[unit]]\nname = \"slow\"\nfmu = \"{f}\"\n[unit.parameters]\nstep_delay = 0.012\n\
             rendezvous = \"{meet}\"\nrendezvous_self = \"slow\"\nrendezvous_peer = \"fast\"\nrendezvous_wait = {wait}\n\
             [[connection]]\nfrom = \"fast.y\"\nto = \"slow.u\"\n\n[output]\nrecord = [\"*.y\", \"*.rendezvous_missed\"]\n",
            stop = 0.01 * steps as f64
        );
        let sys = system(dir.path(), &text);
        let out = dir.path().join("out");
        let report = run_to(&sys, RunOptions::new(&out)).unwrap();
        assert_eq!(report.outcome.macro_steps, steps as u64);
        let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
        let missed = |u: &str| last[header.iter().position(|h| *h == format!("{u}.rendezvous_missed")).unwrap()].parse::<f64>().unwrap();
        (missed("fast"), missed("slow"), report.summary["instances"].clone())
    };
    // serially, with a short wait: the first unit (in unit order, `fast`) misses every step
    let (fast_missed, slow_missed, _) = run(1, 3, 0.05);
    assert_eq!((fast_missed, slow_missed), (3.0, 0.0), "serial rendezvous");
    let (fast_missed, slow_missed, s) = run(2, 20, 5.0);
    assert_eq!((fast_missed, slow_missed), (0.0, 0.0), "on two threads every step met its peer's: the units stepped at once");
    let step_time = |u: &str| s[u]["call_time_by_function_s"]["fmi2DoStep"].as_f64().unwrap();
    let (fast, slow) = (step_time("fast"), step_time("slow"));
    eprintln!("fmi2DoStep: fast {fast} s, slow {slow} s");
    // A sleep lasts at least its time and overshoots by the machine's wake-up
    // latency (measured: 0.1 ms per sleep at load 2, 3.2 ms at load 7). Each
    // unit's time is at least its own sleeps; the fast unit's stays below the
    // slow unit's 240 ms, which it would reach if it were billed the whole
    // list of jobs (both units' steps) rather than its own calls.
    assert!((0.080..0.240).contains(&fast), "fast unit's fmi2DoStep time {fast} s, expected 20 x 4 ms");
    assert!(slow >= 0.240, "slow unit's fmi2DoStep time {slow} s, expected 20 x 12 ms");
}

#[test]
fn model_exchange_and_isolated_units_are_bit_identical_on_two_threads() {
    // Reference FMUs: VanDerPol and Dahlquist wrapped as model exchange (the
    // master's BDF and Dormand-Prince), Feedthrough isolated in a `cosim-host`
    // processes, one fed by VanDerPol's x0, one by its x1 (one propagation level
    // of two units of the same outputs), under error control with rollback.
    let fmu = |name: &str| reference_fmu_in("COSIM_REFERENCE_FMUS", name).display().to_string();
    let (vdp, dq, ft) = (fmu("VanDerPol"), fmu("Dahlquist"), fmu("Feedthrough"));
    let text = |threads: usize| {
        format!(
            "[simulation]\nstop_time = 2.0\n\n[algorithm]\nthreads = {threads}\nextrapolation = 1\nstep = 1e-3\nrtol = 1e-4\natol = 1e-6\n\n\
             [[unit]]\nname = \"vdp\"\nfmu = \"{vdp}\"\nkind = \"model-exchange\"\n\
             [[unit]]\nname = \"dq\"\nfmu = \"{dq}\"\nkind = \"model-exchange\"\nsolver = \"rk45\"\n\
             [[unit]]\nname = \"ft1\"\nfmu = \"{ft}\"\nisolate = true\n\
             [[unit]]\nname = \"ft2\"\nfmu = \"{ft}\"\nisolate = true\n\
             [[connection]]\nfrom = \"vdp.x0\"\nto = \"ft1.Float64_continuous_input\"\n\
             [[connection]]\nfrom = \"vdp.x1\"\nto = \"ft2.Float64_continuous_input\"\n\n\
             [output]\nrecord = [\"vdp.x0\", \"dq.x\", \"ft1.Float64_continuous_output\", \"ft2.Float64_continuous_output\"]\n"
        )
    };
    let mut runs = Vec::new();
    for threads in [1, 2] {
        let dir = tempfile::tempdir().unwrap();
        let sys = system(dir.path(), &text(threads));
        assert_eq!(sys.ordering.levels, vec![vec![2, 3]]);
        let (outcome, rec) = run(&sys, None);
        assert!(matches!(outcome.status, cosim::algorithm::Status::Completed), "threads = {threads}: {:?}", outcome.status);
        let rows: Vec<Vec<u64>> = rec.rows.iter().map(|r| r.iter().map(|x| x.to_bits()).collect()).collect();
        runs.push((outcome.macro_steps, outcome.rejected_steps, rec.times.iter().map(|t| t.to_bits()).collect::<Vec<_>>(), rows));
    }
    assert!(runs[0].0 > 10 && !runs[0].3.is_empty(), "the run made {} steps", runs[0].0);
    assert_eq!(runs[0], runs[1], "model exchange and isolated units: threads = 1 and 2 differ");
}
