//! What `cosim::run::run` writes about a run, read back from the output
//! folder: the `recording` entry of `summary.json` with and without settling
//! cycles, per-unit entries that belong to their own unit, the failure
//! record of an isolated unit whose host crashed or hung, the failure's
//! cycle angle centred on 0, and the manifest of the files a run wrote (what
//! the next run into the folder removes, and what it leaves).
//!
//! `test_faulty`'s `y` integrates 1 (its input is 0), so `y = t - start_time`
//! exactly on a grid of binary fractions: the cycle counts and times below
//! follow by hand.

mod common;
use common::*;
use cosim::run::{run, RunOptions};
use serde_json::Value;
use std::f64::consts::PI;
use std::path::Path;

/// `test_faulty` as unit `f` from `start` in steps of 0.25 s (output on the
/// same grid), with `simulation` keys after `start_time`, its `parameters` and
/// `more` text after the unit (a second unit, connections).
fn faulty(start: f64, simulation: &str, parameters: &str, more: &str) -> String {
    format!(
        "[simulation]\nstart_time = {start:?}\n{simulation}\n\n[algorithm]\nstep = 0.25\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\n{parameters}\n\n{more}\n[output]\ninterval = 0.25\n",
        fmu("test_faulty")
    )
}

/// Run scenario `text` into `dir/out`; the summary.
fn run_in(dir: &Path, text: &str) -> Value {
    let sys = system(dir, text);
    let out = dir.join("out");
    let report = run(&sys, RunOptions { host: Some(env!("CARGO_BIN_EXE_cosim-host").into()), ..RunOptions::new(&out) }).expect("the output folder is writable");
    assert_eq!(report.summary, summary(&out), "summary.json is the report's summary");
    report.summary
}

const CYCLE: &str = "cycle_variable = \"f.y\"\ncycle_period = \"4pi\"";

fn close(a: &Value, b: f64, what: &str) {
    let a = a.as_f64().unwrap_or_else(|| panic!("{what}: not a number: {a}"));
    assert!((a - b).abs() < 1e-12 * b.abs().max(1.0), "{what}: {a}, expected {b}");
}

#[test]
fn recording_after_settling_cycles_says_when_it_began_and_after_how_many_cycles() {
    // From t0 = 1 s, y = t - 1: one settling cycle of 4 pi = 12.566 s ends at the
    // first grid point past it, y = 12.75 (51 steps of 0.25), t = 13.75 s. Recording
    // begins there: settling took 12.75 s and 12.75 / (4 pi) = 1.0146 cycles.
    let d = tempfile::tempdir().unwrap();
    let s = run_in(d.path(), &faulty(1.0, &format!("cycles = 1\nsettle_cycles = 1\n{CYCLE}"), "", ""));
    let r = &s["recording"];
    assert_eq!(r["began"], true, "{r}");
    close(&r["time"], 13.75, "recording.time");
    close(&r["settling_time_s"], 12.75, "recording.settling_time_s");
    close(&r["settling_cycles"], 12.75 / (4.0 * PI), "recording.settling_cycles");
    // The first row of results.csv is the first recorded point.
    let csv = std::fs::read_to_string(d.path().join("out/results.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap().starts_with("13.75,"), "{csv}");

    // Adaptive settling with settle_cycles = 0 settles too (at least two cycles
    // are compared); y grows, so it never agrees and stops at max_settle_cycles =
    // 2: y = 8 pi = 25.13 -> 25.25 on the grid, from t0 = 0.
    let adaptive = format!("cycles = 1\nsettle_cycles = 0\n{CYCLE}\nsettle_tolerance = 1e-3\nmax_settle_cycles = 2\nsettle_signals = [\"f.y\"]");
    let s = run_in(d.path(), &faulty(0.0, &adaptive, "", ""));
    let r = &s["recording"];
    close(&r["time"], 25.25, "adaptive: recording.time");
    close(&r["settling_time_s"], 25.25, "adaptive: recording.settling_time_s");
    close(&r["settling_cycles"], 25.25 / (4.0 * PI), "adaptive: recording.settling_cycles");
}

#[test]
fn settling_cycles_are_counted_from_the_cycle_variables_start_angle() {
    // The cycle variable need not start at 0: `g.z = f.y + 2` (test_faulty's
    // feedthrough output, gain 1 and offset 2, fed by `f.y = t - 1`) starts at
    // 2 rad. Counted from there, as the first test's run: recording begins at
    // 13.75 s after 12.75 s and 12.75 / (4 pi) cycles (not (12.75 + 2 + 2) / (4 pi),
    // nor counted from 0: (12.75 + 2) / (4 pi)).
    let d = tempfile::tempdir().unwrap();
    let more = format!(
        "[[unit]]\nname = \"g\"\nfmu = \"{}\"\n[unit.parameters]\ngain = 1.0\noffset = 2.0\n\n[[connection]]\nfrom = \"f.y\"\nto = \"g.u\"\n",
        fmu("test_faulty")
    );
    let sim = "cycles = 1\nsettle_cycles = 1\ncycle_variable = \"g.z\"\ncycle_period = \"4pi\"";
    let s = run_in(d.path(), &faulty(1.0, sim, "", &more));
    let r = &s["recording"];
    assert_eq!(r["began"], true, "{r}");
    close(&r["time"], 13.75, "recording.time");
    close(&r["settling_time_s"], 12.75, "recording.settling_time_s");
    close(&r["settling_cycles"], 12.75 / (4.0 * PI), "recording.settling_cycles");
}

#[test]
fn without_settling_recording_begins_at_the_start_and_counts_no_settling() {
    // Cycles without settle_cycles, and a cycle variable counted under a stop
    // time: recording begins at t0 = 0.5, the entry has no settling keys.
    let d = tempfile::tempdir().unwrap();
    for sim in [format!("cycles = 1\n{CYCLE}"), format!("stop_time = 2.0\n{CYCLE}"), "stop_time = 2.0".to_string()] {
        let s = run_in(d.path(), &faulty(0.5, &sim, "", ""));
        assert_eq!(s["status"], "completed", "{sim}: {s}");
        // Nothing to warn of: a cycles run without a time bound ends by its
        // cycles, before no bound.
        assert_eq!(s["warnings"], serde_json::json!([]), "{sim}");
        let r = s["recording"].as_object().unwrap();
        assert_eq!(r.len(), 2, "{sim}: {r:?}");
        assert_eq!((&r["began"], r["time"].as_f64()), (&Value::Bool(true), Some(0.5)), "{sim}: {r:?}");
    }
}

#[test]
fn a_run_that_stops_while_settling_warns_and_says_how_far_it_got() {
    // The unit asks to stop at t = 5 s, inside the first settling cycle (4 pi =
    // 12.57 s): no row, a warning, and 5 / (4 pi) = 0.398 cycles settled in 5 s.
    let d = tempfile::tempdir().unwrap();
    let settle = format!("cycles = 1\nsettle_cycles = 1\n{CYCLE}");
    let s = run_in(d.path(), &faulty(0.0, &settle, "terminate_time = 5.0", ""));
    assert_eq!(s["status"], "terminated", "{s}");
    let r = &s["recording"];
    assert_eq!(r["began"], false, "{r}");
    close(&r["settling_time_s"], 5.0, "recording.settling_time_s");
    close(&r["settling_cycles"], 5.0 / (4.0 * PI), "recording.settling_cycles");
    let w = s["warnings"].to_string();
    assert!(w.contains("the run stopped at t = 5 s before recording began: it was still settling (0.398 settling cycles in 5.000000 s; settle_cycles = 1)"), "{w}");
    assert_eq!(s["results"]["rows"], 0);

    // The same run failing at t = 5 s: recording never began, but a failure is
    // no early stop to warn about (the failure says what happened).
    let s = run_in(d.path(), &faulty(0.0, &settle, "error_time = 5.0", ""));
    assert_eq!(s["status"], "failed", "{s}");
    assert_eq!(s["recording"]["began"], false);
    close(&s["recording"]["settling_time_s"], 5.0, "failed: recording.settling_time_s");
    assert!(s["recording"].get("settling_cycles").is_none(), "{}", s["recording"]);
    assert!(!s["warnings"].to_string().contains("before recording began"), "{}", s["warnings"]);

    // A stop time without cycles ending early: nothing was settling, no warning.
    let s = run_in(d.path(), &faulty(0.0, "stop_time = 10.0", "terminate_time = 5.0", ""));
    assert_eq!(s["status"], "terminated", "{s}");
    assert_eq!(s["warnings"].as_array().map(Vec::len), Some(0), "{}", s["warnings"]);
}

/// Two more units for [`faulty`]'s `more`: `t` (test_types, no messages) and `g`
/// (test_faulty, a warning in every step from t = 0).
fn silent_and_warning_units() -> String {
    format!(
        "[[unit]]\nname = \"t\"\nfmu = \"{}\"\n\n[[unit]]\nname = \"g\"\nfmu = \"{}\"\n[unit.parameters]\nwarn_time = 0.0\n",
        fmu("test_types"),
        fmu("test_faulty")
    )
}

#[test]
fn each_unit_gets_its_own_calls_and_a_failure_its_own_unit_log() {
    // Two units of different FMUs: `t` (test_types) reads Integer, Boolean
    // and String outputs, `f` (test_faulty) Reals only. `g` warns in every step
    // from t = 0; `f` fails at t = 1 s. The failure's log is `f`'s, without `g`'s warnings.
    let d = tempfile::tempdir().unwrap();
    let more = silent_and_warning_units();
    // `f` warns too, from t = 0.5 s: its own recent messages are in the failure's log.
    let s = run_in(d.path(), &faulty(0.0, "stop_time = 2.0", "error_time = 1.0\nwarn_time = 0.5", &more));
    assert_eq!(s["status"], "failed", "{s}");
    let calls = |u: &str| s["instances"][u]["calls"].as_object().unwrap_or_else(|| panic!("no calls of {u}: {s}")).clone();
    assert!(calls("t").contains_key("fmi2GetString") && !calls("f").contains_key("fmi2GetString"), "{s}");
    assert!(s["instances"]["t"]["fmu"].as_str().unwrap().ends_with("test_types.fmu"));
    let f = &s["failure"];
    assert_eq!(f["unit"], "f", "{f}");
    let log = f["log"].to_string();
    assert!(log.contains("deliberate failure") && !log.contains("warn_time = 0 s"), "the failure's log holds another unit's messages: {log}");
    assert!(log.contains("warn_time = 0.5 s passed at t = 0.75 s"), "the failure's log lacks its unit's recent messages: {log}");
}

#[test]
fn a_unit_whose_output_goes_nan_gets_its_own_recent_messages_in_the_failures_log() {
    // A NaN output is found by the master, not returned by a call, so the failure
    // carries no messages of its own: the failure's log is the unit's recent log
    // alone. `t` (no messages) and `g` (warning from t = 0) beside it; `f` warns
    // from t = 0.5 s and its output is NaN from t = 1 s.
    let d = tempfile::tempdir().unwrap();
    let more = silent_and_warning_units();
    let s = run_in(d.path(), &faulty(0.0, "stop_time = 2.0", "nan_time = 1.0\nwarn_time = 0.5", &more));
    assert_eq!(s["status"], "failed", "{s}");
    let f = &s["failure"];
    assert_eq!(f["unit"], "f", "{f}");
    let log = f["log"].to_string();
    assert!(!log.contains("warn_time = 0 s"), "the failure's log holds another unit's messages: {log}");
    assert!(log.contains("warn_time = 0.5 s passed at t = 0.75 s"), "the failure's log lacks its unit's recent messages: {log}");
}

#[test]
fn power_loss_means_and_column_units_belong_to_their_own_unit() {
    // Two units, the power loss of `f` only: its `z` = offset = 3 W (input 0),
    // whose time mean is 3; `g` has no power_loss entry.
    let d = tempfile::tempdir().unwrap();
    let more = format!("[[unit]]\nname = \"g\"\nfmu = \"{}\"\n\n[engine]\npower_loss = [\"f.z\"]\n", fmu("test_faulty"));
    let s = run_in(d.path(), &faulty(0.0, "stop_time = 1.0", "offset = 3.0", &more));
    assert_eq!(s["instances"]["f"]["power_loss"], 3.0, "{}", s["instances"]);
    assert!(s["instances"]["g"].get("power_loss").is_none(), "{}", s["instances"]);
    // The recorded columns' declared units and types (test_osc_mass1/2: x1, x2 in m).
    let s = run_in(d.path(), &oscillator(0.1, "step = 0.01", "", "", ""));
    assert_eq!(s["results"]["units"], serde_json::json!(["m", "m"]));
    assert_eq!(s["results"]["types"], serde_json::json!(["Real", "Real"]));
}

#[test]
fn a_failure_gives_the_angle_in_the_cycle_centred_on_zero() {
    // A 4 pi cycle spans 720 degrees, reported in [-360, 360). Failing when
    // passing t = 8 s (y = 8 rad = 458.37 deg): 458.37 - 720 = -261.63 deg.
    let d = tempfile::tempdir().unwrap();
    let s = run_in(d.path(), &faulty(0.0, &format!("cycles = 1\n{CYCLE}"), "error_time = 8.0", ""));
    let deg = s["failure"]["cycle_angle_deg"].as_f64().unwrap();
    // The step that fails is the one passing 8 s: it ends at 8.25 (y = 8 at its start,
    // the angle the master read last).
    assert!((deg - (8f64.to_degrees() - 720.0)).abs() < 1e-9, "{deg}");
}

#[test]
fn an_isolated_unit_whose_host_crashes_or_hangs_is_reported_with_how_it_ended() {
    let d = tempfile::tempdir().unwrap();
    let isolated = |parameters: &str, hosting: &str| faulty(0.0, "stop_time = 2.0", parameters, "").replace("[unit.parameters]", &format!("{hosting}\n[unit.parameters]"));
    let s = run_in(d.path(), &isolated("crash_time = 0.5\ncrash_kind = \"segfault\"", "isolate = true"));
    let f = &s["failure"];
    assert_eq!((&f["crash"]["signal"], &f["crash"]["signal_number"]), (&Value::from("SIGSEGV"), &Value::from(11)), "{f}");
    assert_eq!(s["instances"]["f"]["isolated"], true);
    // A hang past timeout_s = 0.5 s: the host is killed.
    let s = run_in(d.path(), &isolated("crash_time = 0.5\ncrash_kind = \"hang\"", "isolate = true\ntimeout_s = 0.5"));
    let f = &s["failure"];
    assert_eq!(f["timeout"]["timeout_s"], 0.5, "{f}");
    assert_eq!(f["timeout"]["call"], "fmi2DoStep", "{f}");
}

/// The manifest's lines, sorted.
fn manifest(out: &Path) -> Vec<String> {
    let mut l: Vec<String> = std::fs::read_to_string(out.join("cosim-files.txt")).unwrap().lines().map(String::from).collect();
    l.sort();
    l
}

#[test]
fn the_manifest_lists_what_the_run_wrote_and_the_next_run_removes_only_that() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    std::fs::create_dir_all(out.join("plots")).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("plots/mine.png"), "mine").unwrap();
    let sys = system(d.path(), &faulty(0.0, "stop_time = 1.0", "", ""));
    // The after-run hook writes a plot, as the report does.
    let with_plot = |name: &'static str| RunOptions {
        after_run: Some(Box::new(move |dir: &Path, _: &Value, _: &cosim::scenario::Scenario| std::fs::write(dir.join("plots").join(name), "plot").map_err(|e| e.to_string()))),
        ..RunOptions::new(&out)
    };
    run(&sys, with_plot("a.png")).unwrap();
    // Written by the run: results, summary, the plot (not the user's files, not the manifest).
    assert_eq!(manifest(&out), ["plots/a.png", "results.csv", "summary.json"]);
    // The next run removes the earlier plot (its hook writes another), keeps the user's files.
    run(&sys, with_plot("b.png")).unwrap();
    assert!(!out.join("plots/a.png").exists(), "the earlier run's plot is left");
    assert!(out.join("notes.txt").exists() && out.join("plots/mine.png").exists(), "a user's file was removed");
    assert_eq!(manifest(&out), ["plots/b.png", "results.csv", "summary.json"]);

    // A folder of an earlier cosim without a manifest: its results, summary,
    // report and PNG/SVG plots are removed; other files stay.
    std::fs::remove_file(out.join("cosim-files.txt")).unwrap();
    std::fs::write(out.join("report.md"), "old").unwrap();
    std::fs::write(out.join("plots/old.svg"), "old").unwrap();
    std::fs::write(out.join("plots/keep.txt"), "mine").unwrap();
    run(&sys, RunOptions::new(&out)).unwrap();
    for gone in ["report.md", "plots/old.svg", "plots/b.png", "plots/mine.png"] {
        assert!(!out.join(gone).exists(), "{gone} left");
    }
    assert!(out.join("plots/keep.txt").exists() && out.join("notes.txt").exists());

    // A folder with neither a manifest nor a summary is no run folder: nothing is removed.
    let other = d.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("report.md"), "mine").unwrap();
    std::fs::write(other.join("results.csv"), "mine").unwrap();
    run(&sys, RunOptions::new(&other)).unwrap();
    assert_eq!(std::fs::read_to_string(other.join("report.md")).unwrap(), "mine");

    // A manifest naming something that cannot be removed (a folder): the run
    // fails naming it, before it writes anything.
    std::fs::create_dir_all(out.join("sub")).unwrap();
    std::fs::write(out.join("cosim-files.txt"), "sub\n").unwrap();
    let e = run(&sys, RunOptions::new(&out)).err().expect("a folder in the manifest, yet the run went on");
    assert!(e.to_string().contains("sub"), "{e}");
}

#[test]
fn the_after_run_hook_is_called_only_for_a_run_with_rows() {
    // The hook plots and reports results.csv: a run that stopped inside its
    // settling cycles (t = 5 s, as above) has no row and gets no call; the
    // same unit without settling has rows and gets one.
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Arc;
    let d = tempfile::tempdir().unwrap();
    for (sim, calls) in [(format!("cycles = 1\nsettle_cycles = 1\n{CYCLE}"), 0), ("stop_time = 1.0".to_string(), 1)] {
        let sys = system(d.path(), &faulty(0.0, &sim, "terminate_time = 5.0", ""));
        let count = Arc::new(AtomicUsize::new(0));
        let seen = count.clone();
        let hook: cosim::run::AfterRun = Box::new(move |_, _, _| {
            seen.fetch_add(1, Ordering::SeqCst);
            Ok(())
        });
        let out = d.path().join("out");
        let report = run(&sys, RunOptions { host: Some(env!("CARGO_BIN_EXE_cosim-host").into()), after_run: Some(hook), ..RunOptions::new(&out) }).unwrap();
        let rows = report.summary["results"]["rows"].as_u64().unwrap();
        assert_eq!((rows > 0, count.load(Ordering::SeqCst)), (calls == 1, calls), "{sim}: {rows} rows");
    }
}

/// An observer that reads every output at every point (the default of
/// `Observer::reads_every_output`): with it in the run, the master reads every
/// output at every attempt, as it did before it deferred the ones that feed nothing.
struct EveryOutput;
impl cosim::observer::Observer for EveryOutput {}

/// At every point with `recording`, whether `a.z = 2 clock.y + 0.5` (test_faulty's
/// `z = gain u + offset` with u = clock.y): the points counted, and the times where not.
struct CheckRecorded {
    clock_y: (usize, usize),
    a_z: (usize, usize),
    seen: std::sync::Arc<std::sync::Mutex<(u32, Vec<f64>)>>,
}
impl cosim::observer::Observer for CheckRecorded {
    fn point(&mut self, view: &cosim::observer::View) {
        if view.recording {
            let (y, z) = (view.outputs[self.clock_y.0][self.clock_y.1], view.outputs[self.a_z.0][self.a_z.1]);
            let mut seen = self.seen.lock().unwrap();
            seen.0 += 1;
            if z != 2.0 * y + 0.5 {
                seen.1.push(view.time);
            }
        }
    }
    fn reads_every_output(&self) -> bool {
        false
    }
}

#[test]
fn outputs_that_feed_nothing_are_current_in_every_recorded_row() {
    // `clock` (test_faulty, no input: y = t) is the cycle variable; `t`
    // (test_types) gets x = clock.y and feeds y = x to `a` (test_faulty), whose
    // `y` is its power_loss. Outputs that feed nothing: `a.z = 2 u + 0.5`,
    // `t.steps`, `t.n_out`, `t.not_b`; the master reads them only where the
    // point may be recorded. Settling is adaptive on `a.y`, which never
    // repeats: it ends after max_settle_cycles = 3, at a point known only when
    // the cycle ends (recording starts there); then fixed settling cycles.
    // Independent check: in every row `a.z` is the unit's formula of the `u`
    // set at that point, `a.z = 2 clock.y + 0.5` (t.y = x exactly; the same
    // floating-point operations as the unit's), so a `z` left from an earlier
    // point fails it; and the rows are byte-equal to those of a run in which an
    // observer makes the master read every output at every attempt.
    let units = |settle: &str| {
        format!(
            "[simulation]\ncycles = 1\ncycle_variable = \"clock.y\"\ncycle_period = \"2pi\"\n{settle}\n\n[algorithm]\nstep = 0.05\nrtol = 1e-3\natol = 1e-3\nmax_step = 0.1\n\n\
             [[unit]]\nname = \"clock\"\nfmu = \"{f}\"\n\n\
             [[unit]]\nname = \"t\"\nfmu = \"{types}\"\n\n\
             [[unit]]\nname = \"a\"\nfmu = \"{f}\"\n[unit.parameters]\ngain = 2.0\noffset = 0.5\n\n\
             [[connection]]\nfrom = \"clock.y\"\nto = \"t.x\"\n[[connection]]\nfrom = \"t.y\"\nto = \"a.u\"\n\n\
             [engine]\npower_loss = [\"a.y\"]\n\n\
             [output]\ninterval = 0.1\nrecord = [\"clock.y\", \"a.y\", \"a.z\", \"t.y\", \"t.steps\", \"t.n_out\", \"t.not_b\"]\n",
            f = fmu("test_faulty"),
            types = fmu("test_types")
        )
    };
    for settle in ["settle_cycles = 1\nsettle_signals = [\"a.y\"]\nsettle_tolerance = 1e-3\nmax_settle_cycles = 3", "settle_cycles = 2"] {
        let d = tempfile::tempdir().unwrap();
        let sys = system(d.path(), &units(settle));
        let run_with = |name: &str, extra: Vec<Box<dyn cosim::observer::Observer>>| {
            let out = d.path().join(name);
            let report = run(&sys, RunOptions { extra, ..RunOptions::new(&out) }).expect("the output folder is writable");
            assert_eq!(report.summary["status"], "completed", "{}", report.summary);
            (std::fs::read_to_string(out.join("results.csv")).unwrap(), report.summary)
        };
        // At every point shown as recording (sampled or not: the last point is
        // written whatever the grid), a.z must be current.
        let at = |unit: &str, name: &str| {
            let u = sys.units.iter().position(|p| p.name == unit).unwrap();
            (u, sys.units[u].output_names.iter().position(|n| n == name).unwrap())
        };
        let seen = std::sync::Arc::new(std::sync::Mutex::new((0u32, Vec::new())));
        let check = CheckRecorded { clock_y: at("clock", "y"), a_z: at("a", "z"), seen: seen.clone() };
        let (deferred, s) = run_with("deferred", vec![Box::new(check)]);
        let (points, stale) = seen.lock().unwrap().clone();
        assert!(points > 60 && stale.is_empty(), "{settle}: {points} recording points, stale at {stale:?}");
        let (every, s_every) = run_with("every", vec![Box::new(EveryOutput)]);
        let rows: Vec<Vec<f64>> = deferred.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
        // One cycle of 2 pi s on a 0.1 s grid: 63 rows and the last point.
        assert!(rows.len() > 60, "{settle}: {} rows", rows.len());
        for r in &rows {
            assert_eq!(r[3], 2.0 * r[1] + 0.5, "{settle}: a.z at t = {} is not that of clock.y there", r[0]);
        }
        assert_eq!(deferred, every, "{settle}: results.csv depends on which outputs were read at unrecorded points");
        assert_eq!(s["macro_steps"], s_every["macro_steps"]);
        // The deferral happened: `t`'s Integer outputs were read only near recorded points.
        let reads = |s: &Value| s["instances"]["t"]["calls"]["fmi2GetInteger"].as_u64().unwrap();
        assert!(reads(&s) < reads(&s_every), "{settle}: {} fmi2GetInteger with deferral, {} without", reads(&s), reads(&s_every));
    }
}
