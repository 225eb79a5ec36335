//! Every bad input and every failure mode through the `cosim` binary: exit
//! code (contract: 0 ok, 1 failed after start, 2 bad input), the message,
//! and that partial results and the summary are written.

mod common;
use common::*;
use std::path::Path;

fn faulty_scenario(params: &str, algorithm: &str, stop: f64) -> String {
    format!(
        "[simulation]\nstop_time = {stop}\n\n[algorithm]\n{algorithm}\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\n{params}\n\n[output]\ninterval = 0.01\n",
        fmu("test_faulty")
    )
}

/// The number of data rows of `results.csv` and the time of the last; every
/// row's time after the one before (a point is written once, a failed run's
/// last point too).
fn csv_last_time(dir: &Path) -> (usize, f64) {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let times: Vec<f64> = lines[1..].iter().map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]), "results.csv times not increasing: {:?}", &times[times.len().saturating_sub(4)..]);
    let last = lines
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap_or(f64::NAN);
    (lines.len() - 1, last)
}

/// Run and expect `code`, with `needle` in stderr.
fn expect(args: &[&str], code: i32, needle: &str) -> String {
    let (c, _out, err) = cli(args);
    assert_eq!(c, code, "exit code for {args:?}; stderr: {err}");
    assert!(
        err.contains(needle),
        "stderr of {args:?} lacks `{needle}`: {err}"
    );
    err
}

#[test]
fn fmi2_error_mid_run_writes_partial_results_and_says_what_failed() {
    let d = tempfile::tempdir().unwrap();
    let s = write(
        d.path(),
        "s.toml",
        &faulty_scenario("error_time = 0.5", "step = 0.01", 1.0),
    );
    let out = d.path().join("out");
    expect(
        &["run", &s, "--out", out.to_str().unwrap()],
        1,
        "deliberate failure",
    );
    let sum = summary(&out);
    assert_eq!(sum["status"], "failed");
    assert_eq!(sum["failure"]["unit"], "f");
    assert_eq!(sum["failure"]["call"], "fmi2DoStep");
    let t = sum["failure"]["time"].as_f64().unwrap();
    assert!((t - 0.5).abs() < 0.011, "failure time {t}");
    assert!(
        sum["failure"]["message"]
            .as_str()
            .unwrap()
            .contains("error_time = 0.5"),
        "{sum}"
    );
    let (rows, last) = csv_last_time(&out);
    assert!(
        rows >= 50 && (last - 0.5).abs() < 0.011,
        "{rows} rows up to {last}"
    );
}

#[test]
fn a_refused_parameter_is_bad_input_with_the_units_message() {
    let d = tempfile::tempdir().unwrap();
    let s = write(
        d.path(),
        "s.toml",
        &oscillator(1.0, "step = 0.01", "m = -1.0", "", ""),
    );
    let out = d.path().join("out");
    expect(
        &["run", &s, "--out", out.to_str().unwrap()],
        2,
        "parameter `m` = -1",
    );
    let sum = summary(&out);
    assert_eq!(sum["failure"]["unit"], "m1");
    assert_eq!(sum["failure"]["call"], "fmi2EnterInitializationMode");
}

/// The same unit as FMI 3.0: refusing its parameter in
/// `fmi3EnterInitializationMode` is bad input too (exit 2), as the contract
/// says for any FMU version; it was exit 1 when only FMI 2.0 calls counted.
#[test]
fn an_fmi3_unit_refusing_a_parameter_is_bad_input() {
    let d = tempfile::tempdir().unwrap();
    let s = write(
        d.path(),
        "s.toml",
        &format!("[simulation]\nstop_time = 1.0\n\n[algorithm]\nstep = 0.01\n\n[[unit]]\nname = \"m1\"\nfmu = \"{}\"\n[unit.parameters]\nm = -1.0\n", fmu3("test_osc_mass1")),
    );
    let out = d.path().join("out");
    expect(&["run", &s, "--out", out.to_str().unwrap()], 2, "parameter `m` = -1");
    let sum = summary(&out);
    assert_eq!(sum["failure"]["unit"], "m1");
    assert_eq!(sum["failure"]["call"], "fmi3EnterInitializationMode");
}

#[test]
fn nan_output_fails_the_run_naming_the_variable() {
    let d = tempfile::tempdir().unwrap();
    let s = write(
        d.path(),
        "s.toml",
        &faulty_scenario("nan_time = 0.3", "step = 0.01", 1.0),
    );
    let out = d.path().join("out");
    expect(
        &["run", &s, "--out", out.to_str().unwrap()],
        1,
        "`y` is NaN",
    );
    let sum = summary(&out);
    assert_eq!(sum["failure"]["unit"], "f");
    assert!((sum["failure"]["time"].as_f64().unwrap() - 0.3).abs() < 0.011);
    let (rows, last) = csv_last_time(&out);
    assert!(rows >= 30, "{rows}");
    // The point where `y` turned NaN is the last row, NaN and all (test_faulty: y = t before it).
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert!((last - 0.3).abs() < 0.011 && text.trim_end().lines().last().unwrap().contains("NaN"), "{}", text.lines().last().unwrap());
}

#[test]
fn discard_is_retried_with_smaller_steps_under_error_control() {
    let d = tempfile::tempdir().unwrap();
    let s = write(
        d.path(),
        "s.toml",
        &faulty_scenario(
            "discard_time = 0.2\ndiscard_max_step = 1e-3",
            "step = 0.01\nrtol = 1e-3",
            0.3,
        ),
    );
    let out = d.path().join("out");
    let (c, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    let sum = summary(&out);
    assert!(sum["rejected_steps"].as_u64().unwrap() > 0);
    assert!((sum["stop_time"].as_f64().unwrap() - 0.3).abs() < 1e-12);
    // With fixed steps a discard cannot be retried: the run fails.
    let s2 = write(
        d.path(),
        "s2.toml",
        &faulty_scenario(
            "discard_time = 0.2\ndiscard_max_step = 1e-3",
            "step = 0.01",
            0.3,
        ),
    );
    let out2 = d.path().join("out2");
    expect(
        &["run", &s2, "--out", out2.to_str().unwrap()],
        1,
        "discarded",
    );
    assert_eq!(summary(&out2)["status"], "failed");
}

fn jump_scenario(on_min_step: &str) -> String {
    let f = fmu("test_faulty");
    format!(
        "[simulation]\nstop_time = 1.0\n[algorithm]\nstep = 0.01\nmin_step = 1e-7\nrtol = 1e-3\natol = 1e-6\n{on_min_step}\n[[unit]]\nname = \"a\"\nfmu = \"{f}\"\n[unit.parameters]\njump_time = 0.5\njump = 1.0\n[[unit]]\nname = \"b\"\nfmu = \"{f}\"\n[[connection]]\nfrom = \"a.y\"\nto = \"b.u\"\n"
    )
}

#[test]
fn a_jump_is_located_and_accepted_and_the_extrapolation_restarts_there() {
    // `a.y` (the integral of 1) jumps by 1 at 0.5 s; `b` integrates it. The
    // default `on_jump = "restart"`: the jump is located to jump_resolution
    // (step / 10 = 1 ms), no step is forced, the summary counts it on its connection.
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), "s.toml", &jump_scenario("extrapolation = 1"));
    let out = d.path().join("out");
    let (c, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    let sum = summary(&out);
    assert_eq!(sum["status"], "completed");
    assert_eq!(sum["forced_steps"], 0, "{sum}");
    assert_eq!(sum["jump_steps"], 1, "{sum}");
    assert_eq!(sum["jumps"][0]["signal"], "a.y -> b.u", "{sum}");
    assert_eq!(sum["jumps"][0]["steps"], 1, "{sum}");
    // The step that carried it is at most 1 ms long and ends after 0.5 s.
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let (header, rows) = (text.lines().next().unwrap(), text.lines().skip(1).collect::<Vec<_>>());
    let time = header.split(',').position(|c| c == "time").unwrap();
    let ay = header.split(',').position(|c| c == "a.y").unwrap();
    let col = |i: usize| -> Vec<f64> { rows.iter().map(|r| r.split(',').nth(i).unwrap().parse().unwrap()).collect() };
    let (times, a) = (col(time), col(ay));
    let k = (0..times.len()).position(|k| a[k] - times[k] > 0.5).unwrap();
    // (It used to end on 0.5 s exactly: the untested start kept the steps on the 0.01 s grid.)
    assert!(times[k - 1] < 0.5 && times[k] >= 0.5 && times[k] - times[k - 1] <= 1e-3 * (1.0 + 1e-9), "{} .. {}", times[k - 1], times[k]);
    // b.y = integral of (1 + a.y) = t + t^2/2 (+ the jump's 1 after 0.5 s), to the
    // coupling error of linear extrapolation at rtol 1e-3 and the located jump (1 ms).
    let by = header.split(',').position(|c| c == "b.y").unwrap();
    let last: f64 = rows.last().unwrap().split(',').nth(by).unwrap().parse().unwrap();
    let exact = 1.0 + 0.5 + 0.5;
    assert!((last - exact).abs() < 2e-3, "b.y(1) = {last}, exact {exact}");
}

#[test]
fn a_jump_is_stepped_over_at_min_step_with_a_warning_or_fails_on_request() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), "s.toml", &jump_scenario("on_jump = \"min_step\""));
    let out = d.path().join("out");
    let (c, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    let sum = summary(&out);
    assert_eq!(sum["status"], "completed");
    assert!(sum["forced_steps"].as_u64().unwrap() >= 1, "{sum}");
    let w = sum["warnings"].to_string();
    assert!(
        w.contains("a.y -> b.u") && w.contains("discontinuity"),
        "{w}"
    );
    // The jump does not shrink with the step: after one retry that did not halve the
    // error the master goes straight to min_step (few rejections, not one per factor 5).
    assert!(sum["rejected_steps"].as_u64().unwrap() < 12, "{sum}");
    let s = write(
        d.path(),
        "s2.toml",
        &jump_scenario("on_jump = \"min_step\"\non_min_step = \"fail\""),
    );
    let out = d.path().join("out2");
    expect(
        &["run", &s, "--out", out.to_str().unwrap()],
        1,
        "a.y -> b.u",
    );
    assert!(summary(&out)["failure"]["message"]
        .as_str()
        .unwrap()
        .contains("error test failed"));
}

#[test]
fn a_unit_asking_to_stop_ends_the_run_cleanly() {
    let d = tempfile::tempdir().unwrap();
    let s = write(
        d.path(),
        "s.toml",
        &faulty_scenario("terminate_time = 0.3", "step = 0.01", 1.0),
    );
    let out = d.path().join("out");
    let (c, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    let sum = summary(&out);
    assert_eq!(sum["status"], "terminated");
    assert!((sum["stop_time"].as_f64().unwrap() - 0.3).abs() < 1e-9);
    assert_eq!(sum["terminated_by"]["unit"], "f");
    // The same when the stopping unit has a connected input.
    let f = fmu("test_faulty");
    let text = format!(
        "[simulation]\nstop_time = 1.0\n[algorithm]\nstep = 0.01\n[[unit]]\nname = \"a\"\nfmu = \"{f}\"\n[unit.parameters]\nterminate_time = 0.3\n[[unit]]\nname = \"b\"\nfmu = \"{f}\"\n[[connection]]\nfrom = \"b.y\"\nto = \"a.u\"\n"
    );
    let s = write(d.path(), "s2.toml", &text);
    let out = d.path().join("out2");
    let (c, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    let sum = summary(&out);
    assert_eq!(sum["terminated_by"]["unit"], "a");
    assert!((sum["stop_time"].as_f64().unwrap() - 0.3).abs() < 1e-9);
}

#[test]
fn cycles_stop_on_the_angle_variable() {
    // y integrates 1 + u = 1, so y = t: 1 cycle (4 pi) ends at t = 4 pi.
    let d = tempfile::tempdir().unwrap();
    let text = faulty_scenario("", "step = 0.01", 1.0)
        .replace("stop_time = 1", "cycles = 1\ncycle_variable = \"f.y\"\ncycle_period = \"4pi\"");
    let s = write(d.path(), "s.toml", &text);
    let out = d.path().join("out");
    let (c, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    let t = summary(&out)["stop_time"].as_f64().unwrap();
    let end = 4.0 * std::f64::consts::PI;
    assert!((end..end + 0.011).contains(&t), "{t}");
}

#[test]
fn a_failure_reports_the_crank_angle_in_the_cycle() {
    // y = t is the "crank angle"; failing when passing t = 1 s: angle 1 rad = 57.3 deg.
    let d = tempfile::tempdir().unwrap();
    let text = faulty_scenario("error_time = 1.0", "step = 0.01", 1.0)
        .replace("stop_time = 1", "cycles = 1\ncycle_variable = \"f.y\"\ncycle_period = \"4pi\"");
    let s = write(d.path(), "s.toml", &text);
    let out = d.path().join("out");
    expect(
        &["run", &s, "--out", out.to_str().unwrap()],
        1,
        "deliberate failure",
    );
    let deg = summary(&out)["failure"]["cycle_angle_deg"]
        .as_f64()
        .unwrap();
    assert!((deg - 1f64.to_degrees()).abs() < 1e-6, "{deg}");
}

#[test]
fn settle_cycles_are_not_recorded_and_stop_overrides_time() {
    // y = t: settle 1 cycle (4 pi s) unrecorded, then record 1 cycle, end at 8 pi.
    let d = tempfile::tempdir().unwrap();
    let text = faulty_scenario("", "step = 0.01", 1.0).replace(
        "stop_time = 1",
        "cycles = 1\nsettle_cycles = 1\ncycle_variable = \"f.y\"\ncycle_period = \"4pi\"",
    );
    let s = write(d.path(), "s.toml", &text);
    let out = d.path().join("out");
    let (c, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let first: f64 = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let pi4 = 4.0 * std::f64::consts::PI;
    assert!(
        (pi4..pi4 + 0.011).contains(&first),
        "first recorded time {first}"
    );
    let t = summary(&out)["stop_time"].as_f64().unwrap();
    assert!((2.0 * pi4..2.0 * pi4 + 0.011).contains(&t), "{t}");
    // --stop replaces the stop time.
    let s = write(
        d.path(),
        "s2.toml",
        &faulty_scenario("", "step = 0.01", 1.0),
    );
    let out = d.path().join("out2");
    let (c, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap(), "--stop", "0.25"]);
    assert_eq!(c, 0, "{err}");
    assert!((summary(&out)["stop_time"].as_f64().unwrap() - 0.25).abs() < 1e-12);
    expect(&["run", &s, "--stop=0"], 2, "--stop");
}

#[test]
fn adaptive_settling_that_never_settles_warns_and_bad_signals_are_bad_input() {
    // y = t grows by 4 pi every cycle: two cycles never agree, so settling ends
    // after max_settle_cycles = 3 with a warning, and recording starts at 3 * 4 pi.
    let d = tempfile::tempdir().unwrap();
    let adaptive = |signals: &str| {
        faulty_scenario("", "step = 0.01", 1.0).replace(
            "stop_time = 1",
            &format!("cycles = 1\nsettle_cycles = 1\ncycle_variable = \"f.y\"\ncycle_period = \"4pi\"\nsettle_tolerance = 1e-3\nmax_settle_cycles = 3\nsettle_signals = [{signals}]"),
        )
    };
    let s = write(d.path(), "s.toml", &adaptive("\"f.y\""));
    let out = d.path().join("out");
    let (c, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    let sum = summary(&out);
    assert_eq!(sum["settling"]["converged"], false, "{sum}");
    assert_eq!(sum["settling"]["cycles"], 3, "{sum}");
    assert_eq!(sum["settling"]["signal"], "f.y", "{sum}");
    assert!(sum["warnings"].to_string().contains("not periodic after 3 settling cycles"), "{}", sum["warnings"]);
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let first: f64 = csv.lines().nth(1).unwrap().split(',').next().unwrap().parse().unwrap();
    let pi4 = 4.0 * std::f64::consts::PI;
    assert!((3.0 * pi4..3.0 * pi4 + 0.011).contains(&first), "first recorded time {first}");
    // A signal that is not there: bad input, exit 2, naming the unit or variable.
    let s = write(d.path(), "s.toml", &adaptive("\"g.y\""));
    expect(&["check", &s], 2, "settle_signals: no unit `g`");
    let s = write(d.path(), "s.toml", &adaptive("\"f.nope\""));
    expect(&["check", &s], 2, "settle_signals: unit `f` has no Real variable `nope`");
}

fn loop_scenario(g1: f64, g2: f64) -> String {
    let f = fmu("test_faulty");
    format!(
        "[simulation]\nstop_time = 0.1\n[algorithm]\nstep = 0.05\n[[unit]]\nname = \"a\"\nfmu = \"{f}\"\n[unit.parameters]\ngain = {g1}\noffset = 1.0\n[[unit]]\nname = \"b\"\nfmu = \"{f}\"\n[unit.parameters]\ngain = {g2}\noffset = 1.0\n[[connection]]\nfrom = \"a.z\"\nto = \"b.u\"\n[[connection]]\nfrom = \"b.z\"\nto = \"a.u\"\n[output]\nrecord = [\"a.z\", \"b.z\"]\n"
    )
}

#[test]
fn algebraic_loop_is_solved_at_initialization_or_reported() {
    // z_a = 0.5 z_b + 1, z_b = 0.5 z_a + 1: the fixed point is z_a = z_b = 2.
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), "s.toml", &loop_scenario(0.5, 0.5));
    let out = d.path().join("out");
    let (c, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let first: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(
        (first[1] - 2.0).abs() < 1e-8 && (first[2] - 2.0).abs() < 1e-8,
        "{first:?}"
    );
    // Gains 2 and 2: the iteration diverges; the run fails with a clear message.
    let s2 = write(d.path(), "s2.toml", &loop_scenario(2.0, 2.0));
    let out2 = d.path().join("out2");
    expect(
        &["run", &s2, "--out", out2.to_str().unwrap()],
        1,
        "did not converge",
    );
    assert_eq!(summary(&out2)["status"], "failed");
}

#[test]
fn bad_scenarios_exit_2_naming_file_line_and_variable() {
    let d = tempfile::tempdir().unwrap();
    let base = oscillator(1.0, "step = 0.01", "", "", "");
    let cases: Vec<(String, &str)> = vec![
        (
            base.replace("[algorithm]\n", "[algorithm]\nstepp = 3\n"),
            "s.toml:5",
        ),
        (
            base.replace("to = \"m2.x1\"", "to = \"m2.nope\""),
            "has no variable `nope`",
        ),
        (
            base.replace("to = \"m2.x1\"", "to = \"m2.x2\""),
            "not an input",
        ),
        (
            base.replace("from = \"m1.x1\"", "from = \"m1.f_c\""),
            "not an output",
        ),
        (
            format!("{base}\n[[connection]]\nfrom = \"m1.x1\"\nto = \"m2.x1\"\n"),
            "input `m2.x1` already has a source",
        ),
        (
            base.replace("from = \"m1.v1\"", "from = \"m1.x1\""),
            "unit mismatch",
        ),
        (
            base.replace("x0 = 1.0", "x0 = \"one\""),
            "is Real but the value",
        ),
        (base.replace("x0 = 1.0", "x1 = 1.0"), "cannot be set"),
        (
            base.replace("record = [\"m1.x1\", \"m2.x2\"]", "record = [\"m3.*\"]"),
            "matches no Real variable",
        ),
        (base.replace("name = \"m2\"", "name = \"m1\""), "used twice"),
        (base.replace("stop_time = 1", "stop_tim = 1"), "stop_tim"),
        (
            base.replace("test_osc_mass2.fmu", "missing.fmu"),
            "missing.fmu",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let s = write(d.path(), "s.toml", text);
        let err = expect(&["check", &s], 2, needle);
        assert!(
            err.contains("s.toml") || err.contains("--set"),
            "case {i}: no file in {err}"
        );
        let out = d.path().join(format!("out{i}"));
        expect(&["run", &s, "--out", out.to_str().unwrap()], 2, needle);
    }
    // The connection error names its line: that of the 2nd [[connection]] header.
    let text = base.replace("to = \"m2.v1\"", "to = \"m2.zz\"");
    let line = text
        .lines()
        .enumerate()
        .filter(|(_, l)| *l == "[[connection]]")
        .nth(1)
        .unwrap()
        .0
        + 1;
    let s = write(d.path(), "s.toml", &text);
    expect(&["check", &s], 2, &format!("s.toml:{line}"));
    // --set errors
    let s = write(d.path(), "s.toml", &base);
    expect(
        &["check", &s, "--set", "m1.nope=3"],
        2,
        "no variable `nope`",
    );
    expect(&["check", &s, "--set", "m9.x0=3"], 2, "no unit `m9`");
    expect(&["check", &s, "--set", "m1.x0=abc"], 2, "is Real");
    let (c, out, _) = cli(&["check", &s, "--set", "m1.x0=0.5"]);
    assert_eq!(c, 0);
    assert!(out.contains("ok"));
    expect(&["run"], 2, "Usage");
}

/// An unpacked copy of test_faulty.fmu to break on purpose.
fn broken_copy(d: &Path, name: &str, edit: impl Fn(&Path)) -> String {
    let dir = d.join(name);
    let file = std::fs::File::open(fmus().join("test_faulty.fmu")).unwrap();
    zip::ZipArchive::new(file).unwrap().extract(&dir).unwrap();
    edit(&dir);
    dir.display().to_string()
}

fn edit_xml(dir: &Path, from: &str, to: &str) {
    let p = dir.join("modelDescription.xml");
    let x = std::fs::read_to_string(&p).unwrap();
    assert!(x.contains(from), "template lacks {from}");
    std::fs::write(&p, x.replacen(from, to, 1)).unwrap();
}

#[test]
fn bad_fmus_exit_2_naming_the_fmu_and_the_cause() {
    let d = tempfile::tempdir().unwrap();
    let fmi1 = broken_copy(d.path(), "fmi1", |p| {
        edit_xml(p, "fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"")
    });
    let fmi3 = broken_copy(d.path(), "fmi3", |p| {
        edit_xml(p, "fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"")
    });
    let me = broken_copy(d.path(), "me", |p| {
        edit_xml(p, "<CoSimulation", "<ModelExchange")
    });
    let nobin = broken_copy(d.path(), "nobin", |p| {
        std::fs::remove_file(p.join("binaries/linux64/test_faulty.so")).unwrap()
    });
    let nosym = broken_copy(d.path(), "nosym", |p| {
        // A real shared library without the FMI functions.
        let libm = [
            "/lib/x86_64-linux-gnu/libm.so.6",
            "/usr/lib/x86_64-linux-gnu/libm.so.6",
            "/lib64/libm.so.6",
        ]
        .into_iter()
        .find(|l| Path::new(l).exists())
        .expect("libm");
        std::fs::copy(libm, p.join("binaries/linux64/test_faulty.so")).unwrap();
    });
    let guid = broken_copy(d.path(), "guid", |p| {
        let x = std::fs::read_to_string(p.join("modelDescription.xml")).unwrap();
        let start = x.find("guid=\"").unwrap() + 6;
        let mut y = x.clone();
        y.replace_range(
            start..start + 1,
            if &x[start..start + 1] == "{" {
                "["
            } else {
                "{"
            },
        );
        std::fs::write(p.join("modelDescription.xml"), y).unwrap();
    });
    let nostart = broken_copy(d.path(), "nostart", |p| {
        let x = std::fs::read_to_string(p.join("modelDescription.xml")).unwrap();
        // Drop the start value of the input `u`.
        let i = x.find("name=\"u\"").unwrap();
        let j = i + x[i..].find("start=\"0.0\"").unwrap();
        let mut y = x.clone();
        y.replace_range(j..j + 11, "");
        std::fs::write(p.join("modelDescription.xml"), y).unwrap();
    });
    let corrupt = d.path().join("corrupt.fmu");
    std::fs::write(&corrupt, b"PK\x03\x04 this is not a zip archive").unwrap();
    let cases: Vec<(String, &str)> = vec![
        (fmi1, "FMI version 1.0 is not supported"),
        // An FMI 2.0 description marked 3.0 is a bad FMI 3.0 description, named.
        (fmi3, "invalid modelDescription.xml: line 2, fmiModelDescription: the required attribute `instantiationToken` is missing"),
        // Declared model exchange, but its library has only the co-simulation functions.
        (me, "does not export `fmi2EnterEventMode` (required by the FMI interface it declares)"),
        (nobin, "no binary for this platform"),
        (nosym, "does not export `fmi2"),
        (nostart, "not connected and has no start value"),
        (corrupt.display().to_string(), "corrupt FMU archive"),
    ];
    for (fmu, needle) in &cases {
        let text =
            faulty_scenario("", "step = 0.01", 0.1).replace(&common::fmu("test_faulty"), fmu);
        let s = write(d.path(), "s.toml", &text);
        let err = expect(&["check", &s], 2, needle);
        assert!(
            err.contains(fmu.as_str()),
            "message does not name the FMU: {err}"
        );
    }
    // A GUID mismatch shows when instantiating: `run` fails with exit 2 and the FMU's own message.
    let text = faulty_scenario("", "step = 0.01", 0.1).replace(&common::fmu("test_faulty"), &guid);
    let s = write(d.path(), "s.toml", &text);
    let out = d.path().join("out");
    expect(
        &["run", &s, "--out", out.to_str().unwrap()],
        2,
        "fmi2Instantiate",
    );
    let sum = summary(&out);
    assert_eq!(sum["failure"]["call"], "fmi2Instantiate");
    assert!(
        sum["failure"]["message"]
            .as_str()
            .unwrap()
            .to_lowercase()
            .contains("guid"),
        "{sum}"
    );
    // inspect names the problem too
    expect(&["inspect", &cases[0].0], 2, "FMI version 1.0");
}

/// Bad input that `cosim check` and `cosim run` must both refuse with exit 2
/// and the same message: the algorithm's bounds (time resolution, output
/// interval, threads), a cycle variable that is not an angle or cannot count
/// cycles from its start value, and `--stop inf`.
#[test]
fn check_and_run_refuse_the_same_nonsense_settings() {
    let d = tempfile::tempdir().unwrap();
    let osc = |alg: &str, out: &str| oscillator(1.0, alg, "", "", out);
    let faulty_cycles = |params: &str, var: &str| {
        format!(
            "[simulation]\ncycles = 1\nstop_time = 1.0\ncycle_variable = \"{var}\"\ncycle_period = \"4pi\"\n\n[algorithm]\nstep = 0.01\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\n{params}\n",
            fmu("test_faulty")
        )
    };
    let cases: Vec<(&str, String, &[&str], &str)> = vec![
        ("min_step", osc("step = 1e-3\nmin_step = 1e-20\nrtol = 1e-4", ""), &[], "below the time resolution"),
        ("step", osc("step = 1e-300", ""), &[], "below the time resolution"),
        ("interval", osc("step = 1e-3\nrtol = 1e-4", "interval = 1e-12"), &[], "interval = 1e-12 s is below min_step"),
        ("threads", osc("step = 1e-3\nthreads = 1000000", ""), &[], "threads = 1000000 exceeds the 2 units"),
        ("stop", osc("step = 1e-3", ""), &["--stop", "inf"], "must be a finite time"),
        ("unit", oscillator(1.0, "step = 1e-3", "", "", "").replace("stop_time = 1", "cycles = 1\ncycle_variable = \"m1.x1\"\ncycle_period = \"4pi\"\nstop_time = 1"), &[], "has unit `m`, not an angle"),
        ("start", faulty_cycles("offset = 1e300", "f.z"), &[], "cannot be counted in floating point"),
    ];
    for (name, text, extra, needle) in cases {
        let s = write(d.path(), &format!("{name}.toml"), &text);
        let mut run_args = vec!["run", s.as_str(), "--out"];
        let out = d.path().join(format!("out_{name}"));
        run_args.push(out.to_str().unwrap());
        if extra.is_empty() {
            expect(&["check", s.as_str()], 2, needle);
        } else {
            // `--stop` is a flag of `run` only (`cosim check` has none): the
            // scenario itself is sound, so check accepts it and run refuses the flag.
            let (code, _, err) = cli(&["check", s.as_str()]);
            assert_eq!(code, 0, "{name}: the scenario without `{extra:?}` is sound: {err}");
        }
        run_args.extend_from_slice(extra);
        expect(&run_args, 2, needle);
    }
}

/// A cycle variable that falls (test_faulty's y = integral of 1 + u with
/// u = -2 falls at 1/s) ends the run saying so, exit 1, instead of cycles
/// that never end.
#[test]
fn a_falling_cycle_variable_ends_the_run_saying_so() {
    let d = tempfile::tempdir().unwrap();
    let text = format!(
        "[simulation]\ncycles = 1\ncycle_variable = \"f.y\"\ncycle_period = \"4pi\"\n\n[algorithm]\nstep = 0.01\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\nu = -2.0\n",
        fmu("test_faulty")
    );
    let s = write(d.path(), "s.toml", &text);
    let out = d.path().join("out");
    expect(&["run", &s, "--out", out.to_str().unwrap()], 1, "decreased from");
    assert_eq!(summary(&out)["status"], "failed");
}

/// A run into a folder holds only its own files: a failed run after a
/// successful one removes every file the earlier run listed in its manifest
/// (here also a figure it made that the failed run does not make), and never
/// touches a file of the user's.
#[test]
fn a_failed_run_into_an_old_folder_leaves_nothing_of_the_earlier_success() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let ok = write(d.path(), "ok.toml", &oscillator(0.5, "step = 0.01", "", "", "interval = 0.01"));
    expect(&["run", &ok, "--out", out.to_str().unwrap()], 0, "completed");
    let manifest = std::fs::read_to_string(out.join("cosim-files.txt")).unwrap();
    for f in ["results.csv", "summary.json", "plots/timeseries.png", "report.html"] {
        assert!(manifest.lines().any(|l| l == f), "{f} not in the manifest:\n{manifest}");
    }
    // An engine figure of the earlier run that the failing one will not redraw.
    std::fs::write(out.join("plots/bearing_orbits.png"), "old").unwrap();
    std::fs::write(out.join("cosim-files.txt"), manifest + "plots/bearing_orbits.png\n").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let bad = write(d.path(), "bad.toml", &faulty_scenario("error_time = 0.0", "step = 0.01", 1.0));
    expect(&["run", &bad, "--out", out.to_str().unwrap()], 1, "deliberate failure");
    assert!(!out.join("plots/bearing_orbits.png").exists(), "a figure of the earlier run survived");
    assert_eq!(summary(&out)["status"], "failed");
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    let manifest = std::fs::read_to_string(out.join("cosim-files.txt")).unwrap();
    assert!(!manifest.contains("notes.txt") && manifest.lines().any(|l| l == "summary.json"), "{manifest}");
}

/// `cosim sweep` refuses a variable varied twice, `--jobs 0` and a stray comma (exit 2).
#[test]
fn sweep_refuses_duplicate_variables_zero_jobs_and_stray_commas() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), "s.toml", &oscillator(0.1, "step = 0.01", "", "", ""));
    expect(&["sweep", &s, "--vary", "m1.k=1,2", "--vary", "m1.k=3"], 2, "already varied");
    expect(&["sweep", &s, "--vary", "m1.k=1,2", "--jobs", "0"], 2, "--jobs 0");
    expect(&["sweep", &s, "--vary", "m1.k=1,2,"], 2, "is empty (a stray comma?)");
}
