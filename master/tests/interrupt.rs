//! Real signals to running `cosim` processes (contract: SIGINT / SIGTERM end
//! a run at the next communication point with results flushed and
//! `summary.json` `status = "interrupted"`; exit 130 / 143; a sweep passes
//! the signal to its runs and writes `sweep.json`).

mod common;
use common::*;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The oscillator for 1e4 s at a 1e-5 s step: hours of work, so only a signal ends it.
fn endless(dir: &Path) -> String {
    let p = dir.join("endless.toml");
    std::fs::write(&p, oscillator(1e4, "step = 1e-5", "", "", "interval = 1e-3")).unwrap();
    p.display().to_string()
}

/// `test_faulty` alone to `stop` s in steps of 0.0625 s with `parameters`, written into `dir`.
fn faulty(dir: &Path, stop: f64, parameters: &str) -> String {
    let text = format!(
        "[simulation]\nstop_time = {stop:?}\n\n[algorithm]\nstep = 0.0625\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\n{parameters}\n\n[output]\ninterval = 0.0625\n",
        fmu("test_faulty")
    );
    write(dir, "faulty.toml", &text)
}

/// Wait until `file` exists and holds at least `lines` lines (the run is under way).
fn wait_for_lines(file: &Path, lines: usize, child: &mut Child) {
    let t0 = Instant::now();
    loop {
        let n = std::fs::read_to_string(file).map(|s| s.lines().count()).unwrap_or(0);
        if n >= lines {
            return;
        }
        if let Ok(Some(st)) = child.try_wait() {
            panic!("{} never reached {lines} lines: the process ended first ({st})", file.display());
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "{} has {n} lines after 120 s", file.display());
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn kill(child: &Child, signal: &str) {
    let st = Command::new("kill").arg(format!("-{signal}")).arg(child.id().to_string()).status().expect("run kill");
    assert!(st.success(), "kill -{signal} failed");
}

/// Exit code of `child`, waiting at most 60 s.
fn exit_code(child: &mut Child) -> i32 {
    let t0 = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            return st.code().unwrap_or(-1);
        }
        if t0.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("no exit 60 s after the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The run's record after a signal: the summary says `interrupted` by which
/// signal and when; results.csv has exactly the rows the summary counts, each
/// complete (as many fields as the header), the last at the time reached.
fn assert_interrupted_record(out: &Path, signal: &str) {
    let s = summary(out);
    assert_eq!(s["status"], "interrupted", "{s}");
    assert_eq!(s["interrupted_by"]["signal"], signal, "{s}");
    let reached = s["stop_time"].as_f64().unwrap();
    assert!(reached > 0.0 && reached < 1e4, "time reached {reached}");
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let fields = lines[0].split(',').count();
    assert!(lines.iter().all(|l| l.split(',').count() == fields), "a cut row in results.csv");
    assert_eq!((lines.len() - 1) as u64, s["results"]["rows"].as_u64().unwrap());
    let last: f64 = lines.last().unwrap().split(',').next().unwrap().parse().unwrap();
    assert_eq!(last, reached, "last row at {last}, summary at {reached}");
}

fn spawn_run(scenario: &str, out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["run", scenario, "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn sigint_and_sigterm_end_a_run_with_its_record_and_exit_130_or_143() {
    let d = tempfile::tempdir().unwrap();
    let s = endless(d.path());
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let out = d.path().join(signal);
        let mut child = spawn_run(&s, &out);
        wait_for_lines(&out.join("results.csv"), 3, &mut child);
        kill(&child, signal);
        assert_eq!(exit_code(&mut child), code, "SIG{signal}");
        assert_interrupted_record(&out, &format!("SIG{signal}"));
    }
}

/// Results are flushed at least once a second, not only when the 1 MiB
/// buffer fills: a slow run (`test_faulty` sleeps 0.25 s per step, about 60
/// bytes a row, so the buffer would fill after hours) shows its rows while it
/// runs. Without the timed flush no row appears before the end (400 s away),
/// and `wait_for_lines` fails after 120 s (seen with the flush deleted).
#[test]
fn a_slow_run_shows_its_rows_while_it_runs() {
    let d = tempfile::tempdir().unwrap();
    let s = faulty(d.path(), 100.0, "step_delay = 0.25");
    let out = d.path().join("out");
    let mut child = spawn_run(&s, &out);
    wait_for_lines(&out.join("results.csv"), 3, &mut child);
    assert!(child.try_wait().unwrap().is_none(), "the run is still going");
    kill(&child, "TERM");
    assert_eq!(exit_code(&mut child), 143);
}

/// Two signals: the second ends the process at once, still with 130. The
/// run is stuck inside a unit call (`test_faulty` hangs in `fmi2DoStep` past
/// t = 0.5 s), so the execution loop never sees the first signal: it must
/// leave the process running, and only the second may end it. Without the
/// second-signal path the process never exits and `exit_code` fails after
/// 60 s (seen: with `register_conditional_shutdown` removed this test fails).
#[test]
fn a_second_sigint_ends_the_process_at_once() {
    let d = tempfile::tempdir().unwrap();
    let s = faulty(d.path(), 1.0, "crash_time = 0.5\ncrash_kind = \"hang\"");
    let out = d.path().join("out");
    let mut child = spawn_run(&s, &out);
    // results.csv is created when the run starts (its rows stay in the buffer:
    // the hang comes before the first timed flush); the hang comes after the
    // first eight steps, which take microseconds, so a second later the run is in it.
    let t0 = Instant::now();
    while !out.join("results.csv").exists() {
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it started");
        assert!(t0.elapsed() < Duration::from_secs(120), "no results.csv after 120 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(1000));
    kill(&child, "INT");
    // One signal only sets the flag, which a run stuck in a unit call never reads.
    std::thread::sleep(Duration::from_millis(1000));
    assert!(child.try_wait().unwrap().is_none(), "one SIGINT must not end a run stuck in a unit call at once");
    kill(&child, "INT");
    assert_eq!(exit_code(&mut child), 130);
    assert!(!out.join("summary.json").exists(), "the second signal exits at once, without writing the summary");
}

/// A sweep of four endless points on two workers, SIGTERM once both runs
/// have rows: exit 143, the two running points interrupted with their own
/// record, the two others not run, and `sweep.json` says so.
#[test]
fn sigterm_to_a_sweep_interrupts_its_runs_and_writes_sweep_json() {
    let d = tempfile::tempdir().unwrap();
    let s = endless(d.path());
    let out = d.path().join("sweep");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["sweep", &s, "--vary", "m1.x0=1,2,3,4", "--jobs", "2", "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    for x in ["1", "2"] {
        wait_for_lines(&out.join(format!("m1.x0={x}")).join("results.csv"), 2, &mut child);
    }
    kill(&child, "TERM");
    assert_eq!(exit_code(&mut child), 143);
    let sweep: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(sweep["interrupted_by"], "SIGTERM");
    let states: Vec<&str> = sweep["points"].as_array().unwrap().iter().map(|p| p["state"].as_str().unwrap()).collect();
    assert_eq!(states, ["interrupted", "interrupted", "not run", "not run"], "{sweep}");
    for x in ["1", "2"] {
        assert_interrupted_record(&out.join(format!("m1.x0={x}")), "SIGTERM");
    }
}

/// On a pipe (no terminal) a run prints a progress line now and then: here
/// every 0.2 s of wall time (COSIM_PROGRESS_SECONDS) during a run of about a
/// second, with time, steps, share done and time left. The figures are the
/// run's: fixed steps of 1e-5 s, so the steps so far are t / 1e-5 (t printed
/// to 1e-6 s), and the share done is t / 3 s (printed to 1 %); no more lines
/// than one per 0.2 s of the run's wall time.
#[test]
fn a_run_on_a_pipe_prints_progress_lines() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("s.toml");
    std::fs::write(&p, oscillator(3.0, "step = 1e-5", "", "", "interval = 1e-2")).unwrap();
    let out = d.path().join("out");
    let t0 = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .env("COSIM_PROGRESS_SECONDS", "0.2")
        .output()
        .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("progress: t = ")).collect();
    assert!(!lines.is_empty() && lines.iter().all(|l| l.contains("macro steps") && l.contains("% done, about")), "{err}");
    assert!(lines.len() as f64 <= wall / 0.2 + 1.0, "{} lines in {wall:.2} s at one per 0.2 s:\n{err}", lines.len());
    for l in &lines {
        // "progress: t = T s, N macro steps, P % done, about L s left"
        let word = |after: &str| -> f64 {
            let rest = &l[l.find(after).unwrap_or_else(|| panic!("no `{after}` in {l}")) + after.len()..];
            rest.split([' ', ',']).next().unwrap().parse().unwrap_or_else(|e| panic!("{l}: {e}"))
        };
        let (t, n, share) = (word("t = "), word("s, "), word(" steps, "));
        assert!((n * 1e-5 - t).abs() <= 1e-6, "{n} steps of 1e-5 s at t = {t}: {l}");
        assert!((share - 100.0 * t / 3.0).abs() <= 0.5 + 1e-9, "{share} % done at t = {t} of 3 s: {l}");
    }
    // A period that is no duration (negative, infinite) is ignored: the default
    // 10 s, so a run of a fraction of a second prints no line (and does not crash).
    std::fs::write(&p, oscillator(0.1, "step = 1e-3", "", "", "")).unwrap();
    for bad in ["-1", "inf"] {
        let o = Command::new(env!("CARGO_BIN_EXE_cosim"))
            .args(["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .env("COSIM_PROGRESS_SECONDS", bad)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success() && !err.contains("progress: "), "COSIM_PROGRESS_SECONDS={bad}: {err}");
    }
}
