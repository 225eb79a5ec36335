//! Isolated units (`isolate = true`, `timeout_s`, `--isolate-all`): the FMU
//! runs in a `cosim-host` child process. A segfault, an abort, an `exit()` or
//! a hang there ends the run with exit 1, the results so far and a summary
//! naming the unit and the signal, for FMI 2.0 and 3.0 co-simulation units
//! and model-exchange units alike; isolated runs are bit-identical to
//! in-process ones (fixed step, error control with rollback, Gauss-Seidel,
//! threads, interface-Jacobian coupling; FMI 3.0 and model exchange too); a
//! leak stays in the host; the host dies with the master; the master never
//! loads an isolated unit's library (one whose constructor aborts fails the
//! run cleanly); a host that stops reading cannot block the master past
//! `timeout_s`.
//!
//! The C fixture `tests/data/faulty_me` (a model-exchange FMU failing on
//! purpose) is compiled here with `cc`.

mod common;
use common::*;
use cosim::algorithm::{Master, Outcome};
use cosim::fmi::{FailStatus, HostExit, Instance};
use cosim::observer::Recorder;
use cosim::scenario::Scenario;
use cosim::system::System;
use std::path::Path;
use std::time::{Duration, Instant};

/// One test_faulty unit `f` stepping by 1/16 s (every time exact in binary),
/// with `unit` lines in its `[[unit]]` table and `params` in its parameters.
fn faulty(params: &str, unit: &str, stop: f64) -> String {
    faulty_in(&fmu("test_faulty"), params, unit, stop)
}

/// As [`faulty`], with the FMU `path` (test_faulty as FMI 2.0 or 3.0, faulty_me).
fn faulty_in(path: &str, params: &str, unit: &str, stop: f64) -> String {
    format!(
        "[simulation]\nstop_time = {stop}\n\n[algorithm]\nstep = 0.0625\n\n[[unit]]\nname = \"f\"\nfmu = \"{path}\"\n{unit}\n[unit.parameters]\n{params}\n\n[output]\ninterval = 0.0625\n"
    )
}

/// test_faulty as FMI 2.0 and as FMI 3.0, each with the name of its step call.
fn faulty_versions() -> [(String, &'static str); 2] {
    [(fmu("test_faulty"), "fmi2DoStep"), (fmu3("test_faulty"), "fmi3DoStep")]
}

fn write(dir: &Path, text: &str) -> String {
    let p = dir.join("s.toml");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// Times of the rows of `results.csv`, a repeated row dropped (a failed run
/// writes its last communication point again when it finishes, in-process too).
fn csv_times(dir: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut t: Vec<f64> = text.lines().skip(1).map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
    t.dedup();
    t
}

fn run_cli(args: &[&str]) -> (i32, String) {
    let (c, _out, err) = cli(args);
    (c, err)
}

#[test]
fn segfault_abort_and_exit_in_an_isolated_unit_end_the_run_with_exit_1_and_a_summary() {
    let cases = [
        ("segfault", "killed by SIGSEGV (signal 11)"),
        ("abort", "killed by SIGABRT (signal 6)"),
        ("exit", "exited with code 3"),
    ];
    for (path, step_call) in faulty_versions() {
        for (kind, how) in cases {
            let d = tempfile::tempdir().unwrap();
            let s = write(d.path(), &faulty_in(&path, &format!("crash_time = 0.5\ncrash_kind = \"{kind}\""), "isolate = true", 1.0));
            let out = d.path().join("out");
            let (code, err) = run_cli(&["run", &s, "--out", out.to_str().unwrap()]);
            let expected = format!("unit `f` crashed: {how} during {step_call} at t = 0.5 s");
            assert_eq!(code, 1, "{kind}: {err}");
            assert!(err.contains(&expected), "{kind}: stderr lacks `{expected}`: {err}");
            let sum = summary(&out);
            assert_eq!(sum["status"], "failed", "{kind}: {sum}");
            assert_eq!(sum["failure"]["unit"], "f");
            assert_eq!(sum["failure"]["call"], step_call);
            assert_eq!(sum["failure"]["time"], 0.5);
            assert!(sum["failure"]["message"].as_str().unwrap().contains(&expected), "{sum}");
            assert_eq!(sum["failure"]["crash"]["description"], how);
            match kind {
                "segfault" => {
                    assert_eq!(sum["failure"]["crash"]["signal"], "SIGSEGV");
                    assert_eq!(sum["failure"]["crash"]["signal_number"], 11);
                }
                "abort" => assert_eq!(sum["failure"]["crash"]["signal"], "SIGABRT"),
                _ => assert_eq!(sum["failure"]["crash"]["exit_code"], 3),
            }
            assert_eq!(sum["instances"]["f"]["isolated"], true);
            // Everything up to the crash is in results.csv: t = 0, 1/16, ..., 0.5.
            let times = csv_times(&out);
            assert_eq!(times, (0..=8).map(|k| k as f64 * 0.0625).collect::<Vec<_>>(), "{kind} {step_call}");
        }
    }
}

/// The fixture `tests/data/faulty_me` built into `dir/name` with the compiler `args`.
fn faulty_me(dir: &Path, name: &str, args: &[&str]) -> String {
    c_fmu(dir, "faulty_me", name, args).display().to_string()
}

#[test]
fn a_crash_or_hang_of_an_isolated_model_exchange_unit_ends_the_run_with_exit_1_and_a_summary() {
    // faulty_me crashes in fmi2GetDerivatives from crash_time = 0.5 s on: the
    // master's integrator (in the host) first evaluates there in the step
    // from 0.4375 s (it lands on every communication point: the unit has an input).
    let d = tempfile::tempdir().unwrap();
    let me = faulty_me(d.path(), "faulty_me", &[]);
    for (kind, unit, how) in [
        (1, "timeout_s = 60", "crashed: killed by SIGSEGV (signal 11)"),
        (2, "timeout_s = 60", "crashed: killed by SIGABRT (signal 6)"),
        (3, "timeout_s = 1", "hung: modelExchangeStep did not return within timeout_s = 1 s"),
    ] {
        let s = write(d.path(), &faulty_in(&me, &format!("crash_time = 0.5\ncrash_kind = {kind}"), unit, 1.0));
        let out = d.path().join(format!("out{kind}"));
        let (code, err) = run_cli(&["run", &s, "--out", out.to_str().unwrap()]);
        assert_eq!(code, 1, "{kind}: {err}");
        let expected = format!("unit `f` {how}");
        assert!(err.contains(&expected), "{kind}: stderr lacks `{expected}`: {err}");
        let sum = summary(&out);
        assert_eq!(sum["status"], "failed", "{sum}");
        assert_eq!((&sum["failure"]["unit"], &sum["failure"]["call"], &sum["failure"]["time"]), (&"f".into(), &"modelExchangeStep".into(), &0.4375.into()), "{sum}");
        assert_eq!(csv_times(&out), (0..=7).map(|k| k as f64 * 0.0625).collect::<Vec<_>>(), "{kind}");
    }
}

#[test]
fn without_isolation_the_same_segfault_kills_the_master() {
    // The control: in-process, the FMU's segfault is the master's, and no summary is written.
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), &faulty("crash_time = 0.5\ncrash_kind = \"segfault\"", "", 1.0));
    let out = d.path().join("out");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_cosim"))
        .env("COSIM_CACHE_DIR", cache_dir())
        .args(["run", &s, "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(st.status.signal(), Some(11), "{:?}", st.status);
    assert!(!out.join("summary.json").exists());
}

#[test]
fn a_hang_with_timeout_s_is_killed_and_fails_the_run_cleanly() {
    for (path, step_call) in faulty_versions() {
        let d = tempfile::tempdir().unwrap();
        // timeout_s implies isolate = true.
        let s = write(d.path(), &faulty_in(&path, "crash_time = 0.5\ncrash_kind = \"hang\"", "timeout_s = 1", 1.0));
        let out = d.path().join("out");
        let started = Instant::now();
        let (code, err) = run_cli(&["run", &s, "--out", out.to_str().unwrap()]);
        let took = started.elapsed();
        let expected = format!("unit `f` hung: {step_call} did not return within timeout_s = 1 s at t = 0.5 s (its host process was killed)");
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(&expected), "stderr lacks `{expected}`: {err}");
        assert!(took >= Duration::from_secs(1) && took < Duration::from_secs(30), "{took:?}");
        let sum = summary(&out);
        assert_eq!(sum["status"], "failed");
        assert_eq!(sum["failure"]["unit"], "f");
        assert_eq!(sum["failure"]["call"], step_call);
        assert_eq!(sum["failure"]["timeout"]["timeout_s"], 1.0);
        assert_eq!(csv_times(&out).len(), 9);
    }
}

#[test]
fn a_generous_timeout_changes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), &faulty("", "timeout_s = 30", 1.0));
    let out = d.path().join("out");
    let (code, err) = run_cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(summary(&out)["status"], "completed");
    assert_eq!(csv_times(&out).len(), 17);
}

#[test]
fn timeout_s_without_isolation_or_out_of_range_is_bad_input_with_the_line() {
    for (unit, needle) in [
        ("isolate = false\ntimeout_s = 1", "timeout_s needs the unit isolated"),
        ("timeout_s = 0", "timeout_s = 0 must be a positive number of seconds"),
        ("timeout_s = -2.5", "must be a positive number of seconds"),
        ("isolate = 1", "expected a boolean"),
    ] {
        let d = tempfile::tempdir().unwrap();
        let s = write(d.path(), &faulty("", unit, 1.0));
        for cmd in ["check", "run"] {
            let out = d.path().join("out");
            let (code, err) = run_cli(&[cmd, &s, "--out", out.to_str().unwrap()][..if cmd == "check" { 2 } else { 4 }]);
            assert_eq!(code, 2, "{cmd} {unit}: {err}");
            assert!(err.contains(needle), "{cmd} {unit}: {err}");
            // The [[unit]] table is on line 7.
            assert!(err.contains("s.toml:"), "{cmd} {unit}: no file:line in {err}");
        }
    }
}

#[test]
fn a_missing_host_executable_is_bad_input_naming_it() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), &faulty("", "isolate = true", 1.0));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cosim"))
        .env("COSIM_CACHE_DIR", cache_dir())
        .env("COSIM_HOST", d.path().join("no-such-host"))
        .args(["check", &s])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("COSIM_HOST") && err.contains("no-such-host"), "{err}");
}

#[test]
fn errors_discards_and_stop_requests_cross_the_process_boundary() {
    // fmi2Error with the unit's own message.
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), &faulty("error_time = 0.5", "isolate = true", 1.0));
    let out = d.path().join("out");
    let (code, err) = run_cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    let sum = summary(&out);
    assert_eq!(sum["failure"]["call"], "fmi2DoStep");
    assert!(sum["failure"]["message"].as_str().unwrap().contains("deliberate failure: error_time = 0.5 s reached"), "{sum}");
    // A stop request (fmi2Discard + fmi2Terminated through fmi2GetBooleanStatus).
    let s = write(d.path(), &faulty("terminate_time = 0.5", "isolate = true", 1.0));
    let (code, err) = run_cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let sum = summary(&out);
    assert_eq!(sum["status"], "terminated");
    assert!(sum["terminated_by"]["message"].as_str().unwrap().contains("terminate_time = 0.5"), "{sum}");
}

/// The scenario text as a System, every unit isolated or not.
fn build(dir: &Path, text: &str, isolate: bool) -> System {
    let path = dir.join("scenario.toml");
    std::fs::write(&path, text).unwrap();
    let mut s = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    if isolate {
        s.isolate_all();
    }
    System::build(s).unwrap_or_else(|e| panic!("{e}"))
}

/// The first unit's FMU loaded in this process (an isolated unit's plan only
/// opened it: its library is loaded in the host alone).
fn loaded(sys: &System) -> std::sync::Arc<cosim::fmi::Fmu> {
    cosim::fmi::Fmu::load(&sys.units[0].fmu.source).unwrap()
}

/// Each unit's calls per FMI function.
type Calls = Vec<(String, std::collections::BTreeMap<&'static str, u64>)>;

/// Run, giving the outcome, the recorded values and each unit's call counts.
fn run_counted(sys: &System) -> (Outcome, Recorder, Calls) {
    let mode = cosim::run::scenario_mode(sys);
    let mut m = Master::new(sys, mode, false).unwrap_or_else(|e| panic!("{e}"));
    let mut rec = Recorder::default();
    let o = m.run(&mut [&mut rec]);
    m.terminate_all();
    let calls = m.call_stats().into_iter().map(|(n, s)| (n, s.counts())).collect();
    (o, rec, calls)
}

/// In-process and isolated runs of `text` give the same steps, rejections,
/// calls and values, bit for bit; returns the in-process outcome and calls.
fn assert_isolated_identical(text: &str) -> (Outcome, Calls) {
    assert_isolated_identical_but_calls_of(text, &[])
}

/// As [`assert_isolated_identical`], without comparing the call counts of the
/// units `me` (model-exchange units: isolated, a step is one request, its FMU
/// calls are made in the host).
fn assert_isolated_identical_but_calls_of(text: &str, me: &[&str]) -> (Outcome, Calls) {
    let d = tempfile::tempdir().unwrap();
    let (o1, r1, c1) = run_counted(&build(d.path(), text, false));
    let (o2, r2, c2) = run_counted(&build(d.path(), text, true));
    assert!(matches!(o1.status, cosim::algorithm::Status::Completed), "{:?}", o1.status);
    assert!(matches!(o2.status, cosim::algorithm::Status::Completed), "{:?}", o2.status);
    assert_eq!((o1.macro_steps, o1.rejected_steps), (o2.macro_steps, o2.rejected_steps));
    let cs = |c: &Calls| c.iter().filter(|(n, _)| !me.contains(&n.as_str())).cloned().collect::<Calls>();
    assert_eq!(cs(&c1), cs(&c2), "call counts");
    assert_eq!(r1.steps.len(), r2.steps.len());
    for (a, b) in r1.steps.iter().zip(&r2.steps) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
    assert_eq!(r1.times.len(), r2.times.len());
    assert!(!r1.rows.is_empty() && !r1.rows[0].is_empty(), "the test needs recorded values");
    for ((ta, a), (tb, b)) in r1.times.iter().zip(&r1.rows).zip(r2.times.iter().zip(&r2.rows)) {
        assert_eq!(ta.to_bits(), tb.to_bits());
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x.to_bits(), y.to_bits(), "t = {ta}: {x} vs {y}");
        }
    }
    (o1, c1)
}

/// The oscillator scenario with the FMI 3.0 builds of its units.
fn oscillator3(stop: f64, algorithm: &str) -> String {
    oscillator(stop, algorithm, "", "", "")
        .replace(&fmu("test_osc_mass1"), &fmu3("test_osc_mass1"))
        .replace(&fmu("test_osc_mass2"), &fmu3("test_osc_mass2"))
}

#[test]
fn isolated_fmi3_units_are_bit_identical_with_rollback_and_reference_fmus() {
    // Jacobi and Gauss-Seidel at a fixed step, and error control with rollback.
    assert_isolated_identical(&oscillator3(2.0, "step = 0.01\nextrapolation = 1"));
    assert_isolated_identical(&oscillator3(2.0, "kind = \"gauss-seidel\"\nstep = 0.01\nextrapolation = 2"));
    let (o, calls) = assert_isolated_identical(&oscillator3(3.0, "extrapolation = 2\nstep = 0.5\nrtol = 1e-5\natol = 1e-7"));
    assert!(o.rejected_steps > 0, "the test needs rejections");
    assert!(calls.iter().all(|(_, c)| c.get("fmi3SetFMUState").copied().unwrap_or(0) > 0), "{calls:?}");
    // The FMI 3.0 Reference FMUs VanDerPol and BouncingBall (its bounces inside
    // the FMU's own steps), every output recorded.
    for model in ["VanDerPol", "BouncingBall"] {
        let f = reference_fmu_in("COSIM_REFERENCE_FMUS3", model);
        let text = format!("[simulation]\nstop_time = 3.0\n[algorithm]\nstep = 0.01\n[[unit]]\nname = \"r\"\nfmu = \"{}\"\n", f.display());
        assert_isolated_identical(&text);
    }
}

#[test]
fn isolated_model_exchange_units_are_bit_identical_with_rollback() {
    // The Reference VanDerPol (FMI 2.0) through its <ModelExchange> interface, integrated
    // by the master's BDF solver (in the host when isolated), fixed step.
    let vdp = reference_fmu_in("COSIM_REFERENCE_FMUS", "VanDerPol");
    let text = format!(
        "[simulation]\nstop_time = 5.0\n[algorithm]\nstep = 0.05\n[[unit]]\nname = \"vdp\"\nfmu = \"{}\"\nkind = \"model-exchange\"\nrtol = 1e-8\n",
        vdp.display()
    );
    assert_isolated_identical_but_calls_of(&text, &["vdp"]);
    // faulty_me (x' = -x + u) driven by the oscillator's m1.x1 under error control:
    // rejections roll the model-exchange unit back too.
    let d = tempfile::tempdir().unwrap();
    let me = faulty_me(d.path(), "faulty_me", &[]);
    let text = oscillator(3.0, "extrapolation = 2\nstep = 0.5\nrtol = 1e-5\natol = 1e-7", "", "", "")
        .replace("[output]\nrecord = [\"m1.x1\", \"m2.x2\"]", &format!("[[unit]]\nname = \"me\"\nfmu = \"{me}\"\n\n[[connection]]\nfrom = \"m1.x1\"\nto = \"me.u\"\n\n[output]\nrecord = [\"m1.x1\", \"m2.x2\", \"me.x\"]"));
    let (o, calls) = assert_isolated_identical_but_calls_of(&text, &["me"]);
    assert!(o.rejected_steps > 0, "the test needs rejections");
    let me_calls = &calls.iter().find(|(n, _)| n == "me").unwrap().1;
    assert!(me_calls.get("fmi2SetFMUstate").copied().unwrap_or(0) > 0, "{me_calls:?}");
}

#[test]
fn an_isolated_fmu_whose_library_aborts_when_loaded_fails_cleanly_and_in_process_kills_the_master() {
    // faulty_me built with a library constructor that calls abort(): the master
    // only reads an isolated unit's description, so the host dies, not the master.
    let d = tempfile::tempdir().unwrap();
    let me = faulty_me(d.path(), "aborts_on_load", &["-DABORT_IN_CONSTRUCTOR"]);
    let s = write(d.path(), &faulty_in(&me, "", "isolate = true", 1.0));
    let out = d.path().join("out");
    let (code, err) = run_cli(&["run", &s, "--out", out.to_str().unwrap()]);
    // An FMU that cannot be instantiated is bad input (exit 2), with a summary.
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("in its host process: killed by SIGABRT (signal 6)"), "{err}");
    let sum = summary(&out);
    assert_eq!(sum["status"], "failed", "{sum}");
    assert_eq!(sum["failure"]["unit"], "f");
    assert_eq!(sum["failure"]["call"], "fmi2Instantiate");
    let (code, _, err) = cli(&["check", &s]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("killed by SIGABRT"), "{err}");
    // In-process the library is loaded by the master itself, and the abort is the
    // master's (SIGABRT, no summary): what isolation is for.
    let s = write(d.path(), &faulty_in(&me, "", "", 1.0));
    let out = d.path().join("out_in_process");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_cosim")).args(["run", &s, "--out", out.to_str().unwrap()]).output().unwrap();
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(st.status.signal(), Some(6), "{:?}", st.status);
    assert!(!out.join("summary.json").exists());
}

#[test]
fn a_host_that_stops_reading_cannot_block_the_master_past_timeout_s() {
    // faulty_me never returns from a set of more than 100 Reals. The first such
    // set (deferred: not waited for) leaves the host stuck in the unit; the
    // second, of 200,000 values (about 2 MB, far more than a pipe's 64 KiB),
    // cannot be written: the write must give up at timeout_s = 1 s and kill the host.
    let d = tempfile::tempdir().unwrap();
    let me = faulty_me(d.path(), "faulty_me", &[]);
    let sys = build(d.path(), &faulty_in(&me, "", "timeout_s = 1", 1.0), false);
    let p = sys.units[0].clone();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut i = Instance::for_unit(&p, false).unwrap();
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        let started = Instant::now();
        let small = vec![2u32; 200];
        assert!(i.set_real(&small, &vec![0.0; 200]).is_ok(), "a set is not waited for");
        let big = vec![2u32; 200_000];
        let r = i.set_real(&big, &vec![0.0; 200_000]);
        let _ = tx.send((r.map_err(|e| (e.call, e.status)), started.elapsed()));
    });
    // Without a bound on the write the thread blocks for ever: give it 20 times timeout_s.
    let (r, took) = rx.recv_timeout(Duration::from_secs(20)).expect("the master blocked writing to a host that does not read");
    assert_eq!(r, Err(("fmi2SetReal", FailStatus::TimedOut { timeout_ms: 1000 })));
    // Measured 1.002 s (the deadline); bound 3 s.
    assert!(took >= Duration::from_secs(1) && took < Duration::from_secs(3), "{took:?}");
}

#[test]
fn a_model_exchange_unit_whose_fmi2_set_fmu_state_fails_keeps_its_integrator_where_it_was() {
    // faulty_me, x' = -x: x(t) = exp(-t). The state is saved at t = 0, the
    // unit steps to 0.5 s, and fmi2SetFMUstate fails (fail_restore = 1): the
    // FMU stays at 0.5 s, and so must the wrapper's integrator (its snapshot of
    // t = 0 is put back only after fmi2SetFMUstate succeeded). The next step
    // then ends at x(1) = exp(-1) (closed form), not at x(0.5) = exp(-0.5) as
    // it would from the snapshot of t = 0. In-process and isolated alike.
    let d = tempfile::tempdir().unwrap();
    let me = faulty_me(d.path(), "faulty_me", &[]);
    for isolate in [false, true] {
        let sys = build(d.path(), &faulty_in(&me, "", "", 1.0), isolate);
        let mut i = Instance::for_unit(&sys.units[0], false).unwrap();
        assert_eq!(i.is_isolated(), isolate);
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        i.save_state(0).unwrap();
        i.do_step(0.0, 0.5).unwrap();
        i.set_integer(&[1], &[1]).unwrap();
        let e = i.restore_state(0).unwrap_err();
        assert_eq!((e.call, e.status), ("fmi2SetFMUstate", FailStatus::Error));
        i.set_integer(&[1], &[0]).unwrap();
        i.do_step(0.5, 0.5).unwrap();
        let mut x = [0.0];
        i.get_real(&[0], &mut x).unwrap();
        // BDF at the default rtol = 1e-6, atol = 1e-8: measured error 3.7e-7; bound 1e-6
        // (from the snapshot of t = 0 it would be exp(-0.5) - exp(-1) = 0.24).
        assert!((x[0] - (-1.0f64).exp()).abs() < 1e-6, "isolate = {isolate}: x(1) = {} (exp(-1) = {})", x[0], (-1.0f64).exp());
    }
}

#[test]
fn isolated_oscillator_is_bit_identical_fixed_step_gauss_seidel_and_threads() {
    assert_isolated_identical(&oscillator(2.0, "step = 0.01\nextrapolation = 1", "", "", ""));
    assert_isolated_identical(&oscillator(2.0, "kind = \"gauss-seidel\"\nstep = 0.01\nextrapolation = 2", "", "", ""));
    assert_isolated_identical(&oscillator(2.0, "step = 0.01\nthreads = 2", "", "", ""));
}

#[test]
fn isolated_oscillator_is_bit_identical_under_error_control_with_rollback() {
    // The rollback test's scenario: a large initial step forces rejections.
    let (o, calls) = assert_isolated_identical(&oscillator(3.0, "extrapolation = 2\nstep = 0.5\nrtol = 1e-5\natol = 1e-7", "", "", ""));
    assert!(o.rejected_steps > 0, "the test needs rejections");
    assert!(calls.iter().all(|(_, c)| c.get("fmi2SetFMUstate").copied().unwrap_or(0) > 0), "{calls:?}");
}

#[test]
fn isolated_coupling_is_bit_identical_with_directional_derivatives_and_rollback() {
    // The stiff oscillator of tests/coupling.rs, coupled through the interface Jacobian.
    let a = 0.01;
    let text = oscillator(
        0.5,
        "extrapolation = 1\nstep = 0.2\nrtol = 1e-3\n[algorithm.atol_for]\n\"m2.f_c\" = 1e4",
        "k = 1.0",
        "m = 1e10\nk = 1e10\nkc = 1e8\ndc = 1e4",
        "",
    )
    .replace("x0 = 0.0\n", &format!("x0 = {a}\n"))
    .replace("x0 = 1.0\n", &format!("x0 = {a}\n"))
        + "\n[[coupling]]\nforce = \"m2\"\nmotion = \"m1\"\n";
    let (o, calls) = assert_isolated_identical(&text);
    assert!(o.rejected_steps > 0, "the test needs rejections");
    let m2 = &calls.iter().find(|(n, _)| n == "m2").unwrap().1;
    assert!(m2.get("fmi2GetDirectionalDerivative").copied().unwrap_or(0) > 0, "{m2:?}");
}

#[test]
fn discard_retry_isolated_is_bit_identical() {
    let text = format!(
        "[simulation]\nstop_time = 0.3\n[algorithm]\nstep = 0.01\nrtol = 1e-3\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\ndiscard_time = 0.2\ndiscard_max_step = 1e-3\n",
        fmu("test_faulty")
    );
    let (o, _) = assert_isolated_identical(&text);
    assert!(o.rejected_steps > 0);
}

#[test]
fn cli_results_csv_isolated_equals_in_process_byte_for_byte() {
    let d = tempfile::tempdir().unwrap();
    let s = d.path().join("osc.toml");
    std::fs::write(&s, oscillator(3.0, "extrapolation = 2\nstep = 0.5\nrtol = 1e-5\natol = 1e-7", "", "", "")).unwrap();
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    let (c, err) = run_cli(&["run", s.to_str().unwrap(), "--out", a.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    let (c, err) = run_cli(&["run", s.to_str().unwrap(), "--isolate-all", "--out", b.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    let (ra, rb) = (std::fs::read(a.join("results.csv")).unwrap(), std::fs::read(b.join("results.csv")).unwrap());
    assert!(ra.len() > 100);
    assert!(ra == rb, "results.csv differ");
    let sb = summary(&b);
    assert_eq!(sb["instances"]["m1"]["isolated"], true);
    assert_eq!(sb["instances"]["m1"]["calls"], summary(&a)["instances"]["m1"]["calls"]);
}

#[test]
fn check_isolate_all_instantiates_in_hosts_and_agrees_with_run() {
    let d = tempfile::tempdir().unwrap();
    let s = d.path().join("osc.toml");
    std::fs::write(&s, oscillator(1.0, "step = 0.01", "", "", "")).unwrap();
    let (c, out, err) = cli(&["check", s.to_str().unwrap(), "--isolate-all"]);
    assert_eq!(c, 0, "{err}");
    assert!(out.contains("isolated (own host process): m1, m2"), "{out}");
    // A parameter the unit refuses: the same exit and message in a host as in-process.
    let bad = write(d.path(), &faulty("crash_kind = \"melt\"", "", 1.0));
    let (c1, _, e1) = cli(&["check", &bad]);
    let (c2, _, e2) = cli(&["check", &bad, "--isolate-all"]);
    assert_eq!((c1, c2), (2, 2), "{e1}\n{e2}");
    for e in [&e1, &e2] {
        assert!(e.contains("must be segfault, abort, exit, hang or leak"), "{e}");
    }
    let out_dir = d.path().join("out");
    let (c3, e3) = run_cli(&["run", &bad, "--isolate-all", "--out", out_dir.to_str().unwrap()]);
    assert_eq!(c3, 2, "{e3}");
    // timeout_s shows in the plan.
    let t = write(d.path(), &faulty("", "timeout_s = 2.5", 1.0));
    let (c, out, err) = cli(&["check", &t]);
    assert_eq!(c, 0, "{err}");
    assert!(out.contains("isolated (own host process): f (timeout 2.5 s per call)"), "{out}");
}

#[test]
fn a_crash_through_the_library_leaves_the_calling_process_alive() {
    let d = tempfile::tempdir().unwrap();
    let sys = build(d.path(), &faulty("crash_time = 0.25\ncrash_kind = \"segfault\"", "", 1.0), true);
    let (o, rec, _) = run_counted(&sys);
    match &o.status {
        cosim::algorithm::Status::Failed(cosim::algorithm::Failure::Call(c)) => {
            assert_eq!(c.status, FailStatus::Crashed(HostExit::Signal(11)));
            assert_eq!((c.instance.as_str(), c.call, c.time), ("f", "fmi2DoStep", 0.25));
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(rec.times.len(), 5);
}

fn rss_bytes(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).unwrap();
    line.split_whitespace().nth(1).unwrap().parse::<u64>().unwrap() * 1024
}

#[test]
fn a_leak_grows_the_host_not_the_master() {
    let d = tempfile::tempdir().unwrap();
    let sys = build(d.path(), &faulty("crash_time = 0\ncrash_kind = \"leak\"", "isolate = true", 1.0), false);
    let steps = 100u64;
    let leaked = steps * test_faulty::LEAK_BYTES as u64;
    let me = std::process::id();
    let settings = sys.units[0].settings.clone();
    let drive = |i: &mut Instance| {
        i.setup_experiment(None, 0.0, None).unwrap();
        for (vr, _, v) in &settings {
            match v {
                cosim::system::Value::Real(x) => i.set_real(&[*vr], &[*x]).unwrap(),
                cosim::system::Value::String(x) => i.set_string(&[*vr], &[x.as_str()]).unwrap(),
                other => panic!("{other:?}"),
            }
        }
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        for k in 0..steps {
            i.do_step(k as f64 * 0.01, 0.01).unwrap();
        }
    };
    // Isolated: the host's resident memory grows by the leak, the master's does not.
    let mut i = Instance::for_unit(&sys.units[0], false).unwrap();
    assert!(i.is_isolated());
    let host = i.host_pid().unwrap();
    assert_eq!(std::fs::read_to_string(format!("/proc/{host}/comm")).unwrap().trim(), "cosim-host");
    let (m0, h0) = (rss_bytes(me), rss_bytes(host));
    drive(&mut i);
    let (m1, h1) = (rss_bytes(me), rss_bytes(host));
    eprintln!("isolated: master {} -> {} MiB, host {} -> {} MiB", m0 >> 20, m1 >> 20, h0 >> 20, h1 >> 20);
    assert!(h1 >= h0 + leaked * 9 / 10, "the host did not leak: {h0} -> {h1}");
    assert!(m1 < m0 + leaked / 5, "the master grew: {m0} -> {m1}");
    drop(i);
    // The host is gone once the instance is dropped.
    assert!(!Path::new(&format!("/proc/{host}/comm")).exists() || proc_state(host) == Some('Z'));
    // The control: in-process, the same leak is the master's.
    let mut l = Instance::new(loaded(&sys), "f", false).unwrap();
    let m2 = rss_bytes(me);
    drive(&mut l);
    let m3 = rss_bytes(me);
    eprintln!("in-process: master {} -> {} MiB", m2 >> 20, m3 >> 20);
    assert!(m3 >= m2 + leaked * 9 / 10, "the in-process leak did not show: {m2} -> {m3}");
}

/// The state letter of a process (`R`, `S`, `Z`...), `None` when it is gone.
fn proc_state(pid: u32) -> Option<char> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    stat.rsplit_once(')')?.1.trim_start().chars().next()
}

/// Child processes of `parent`.
fn children(parent: u32) -> Vec<u32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else { continue };
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else { continue };
        let Some((_, rest)) = stat.rsplit_once(')') else { continue };
        let ppid = rest.split_whitespace().nth(1).and_then(|p| p.parse::<u32>().ok());
        if ppid == Some(parent) {
            out.push(pid);
        }
    }
    out
}

#[test]
fn the_host_dies_when_the_master_is_killed() {
    // A unit hung without timeout_s: the master waits for ever, as in-process. Kill it
    // with SIGKILL (no chance to clean up): its host must not outlive it.
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), &faulty("crash_time = 0.5\ncrash_kind = \"hang\"", "isolate = true", 1.0));
    let out = d.path().join("out");
    let mut master = std::process::Command::new(env!("CARGO_BIN_EXE_cosim"))
        .env("COSIM_CACHE_DIR", cache_dir())
        .args(["run", &s, "--out", out.to_str().unwrap()])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    let host = loop {
        let hosts: Vec<u32> = children(master.id())
            .into_iter()
            .filter(|p| std::fs::read_to_string(format!("/proc/{p}/comm")).is_ok_and(|c| c.trim() == "cosim-host"))
            .collect();
        if let Some(&h) = hosts.first() {
            break h;
        }
        assert!(Instant::now() < deadline, "no cosim-host child appeared");
        std::thread::sleep(Duration::from_millis(20));
    };
    // Let it reach the hang.
    std::thread::sleep(Duration::from_millis(500));
    assert!(master.try_wait().unwrap().is_none(), "the master should be blocked in the hung call");
    master.kill().unwrap();
    master.wait().unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    while !matches!(proc_state(host), None | Some('Z')) {
        assert!(Instant::now() < deadline, "cosim-host {host} outlived its master");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn sweep_passes_isolate_all_to_its_points() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), &faulty("", "", 0.5));
    let out = d.path().join("study");
    let (c, _, err) = cli(&["sweep", &s, "--vary", "f.gain=1,2", "--isolate-all", "--jobs", "1", "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    for label in ["f.gain=1", "f.gain=2"] {
        let sum = summary(&out.join(label));
        assert_eq!(sum["status"], "completed", "{sum}");
        assert_eq!(sum["instances"]["f"]["isolated"], true, "{label}");
    }
}

#[test]
fn a_failed_deferred_set_is_reported_under_its_own_name_at_the_next_call() {
    // fmi2Set* calls are sent without waiting for their reply; a failure is
    // reported by the next waited-for call, under the set's own name, time and
    // messages, exactly as the in-process call reports it at once.
    let d = tempfile::tempdir().unwrap();
    let sys = build(d.path(), &faulty("", "isolate = true", 1.0), false);
    let start = |i: &mut Instance| {
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        i.do_step(0.0, 0.25).unwrap();
    };
    let mut local = Instance::new(loaded(&sys), "f", false).unwrap();
    start(&mut local);
    let expected = local.set_real(&[99_999], &[1.0]).unwrap_err();
    let mut remote = Instance::for_unit(&sys.units[0], false).unwrap();
    assert!(remote.is_isolated());
    start(&mut remote);
    assert!(remote.set_real(&[99_999], &[1.0]).is_ok(), "a set is not waited for");
    let got = remote.do_step(0.25, 0.25).unwrap_err();
    assert_eq!((got.call, got.status, got.time), (expected.call, expected.status, expected.time));
    assert_eq!(got.call, "fmi2SetReal");
    assert_eq!(got.messages, expected.messages);
    assert!(!got.messages.is_empty());
    // The host goes on answering afterwards (the unit's own state machine decides what it allows).
    let mut y = [0.0];
    let vr = sys.units[0].fmu.md.variables.iter().find(|v| v.name == "y").unwrap().vr;
    let mut y_local = [0.0];
    assert_eq!(remote.get_real(&[vr], &mut y).is_ok(), local.get_real(&[vr], &mut y_local).is_ok());
    assert_eq!(y[0].to_bits(), y_local[0].to_bits());
}

#[test]
fn ctrl_c_to_the_whole_process_group_interrupts_an_isolated_run_cleanly() {
    // A terminal's Ctrl-C reaches every process of the foreground group: the
    // hosts ignore it, the master ends the run at the next communication point.
    use std::os::unix::process::CommandExt;
    let d = tempfile::tempdir().unwrap();
    let s = d.path().join("osc.toml");
    std::fs::write(&s, oscillator(1e6, "step = 0.001", "", "", "interval = 1.0")).unwrap();
    let out = d.path().join("out");
    let mut master = std::process::Command::new(env!("CARGO_BIN_EXE_cosim"))
        .env("COSIM_CACHE_DIR", cache_dir())
        .args(["run", s.to_str().unwrap(), "--isolate-all", "--out", out.to_str().unwrap()])
        .stderr(std::process::Stdio::null())
        .process_group(0)
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while children(master.id()).len() < 2 || !out.join("results.csv").exists() {
        assert!(Instant::now() < deadline, "the hosts did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(500));
    let group = nix::unistd::Pid::from_raw(-(master.id() as i32));
    nix::sys::signal::kill(group, nix::sys::signal::Signal::SIGINT).unwrap();
    let st = master.wait().unwrap();
    assert_eq!(st.code(), Some(130), "{st:?}");
    let sum = summary(&out);
    assert_eq!(sum["status"], "interrupted", "{sum}");
    assert_eq!(sum["interrupted_by"]["signal"], "SIGINT");
}
