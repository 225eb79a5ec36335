//! The engine conventions are the scenario's to declare, never found by name:
//! a unit called `crank` with a `theta` output is an ordinary unit without
//! `[engine]`; cycles and settling count any growing variable by its own
//! `cycle_period`; the keys' errors name the file and line (exit 2); SSP
//! archives carry them.

mod common;
use common::*;
use std::f64::consts::PI;
use std::path::Path;

/// An unpacked copy of `test_faulty` whose outputs `y` (the integral of 1 + u,
/// so y = t with u = 0) and `z` (gain u + offset) are renamed `theta` and
/// `power_loss`: to a name-based master it looks like a crank train with a
/// friction output. The FMU calls variables by value reference only, so the
/// names change nothing it computes.
fn crank_lookalike(d: &Path) -> String {
    let dir = d.join("lookalike");
    let file = std::fs::File::open(fmus().join("test_faulty.fmu")).unwrap();
    zip::ZipArchive::new(file).unwrap().extract(&dir).unwrap();
    let p = dir.join("modelDescription.xml");
    let x = std::fs::read_to_string(&p).unwrap();
    assert!(x.contains(r#"name="y""#) && x.contains(r#"name="z""#));
    std::fs::write(&p, x.replace(r#"name="y""#, r#"name="theta""#).replace(r#"name="z""#, r#"name="power_loss""#)).unwrap();
    dir.display().to_string()
}

fn lookalike_scenario(fmu: &str, params: &str, engine: &str) -> String {
    format!("[simulation]\nstop_time = 1.0\n\n[algorithm]\nstep = 0.01\n\n[[unit]]\nname = \"crank\"\nfmu = \"{fmu}\"\n[unit.parameters]\noffset = 7.0\n{params}\n\n[output]\ninterval = 0.01\n{engine}")
}

#[test]
fn a_unit_named_crank_with_a_theta_is_not_an_engine_without_the_engine_table() {
    let d = tempfile::tempdir().unwrap();
    let fmu = crank_lookalike(d.path());
    // A successful run: no engine report, no engine section, no power-loss mean.
    let s = write(d.path(), "plain.toml", &lookalike_scenario(&fmu, "", ""));
    let out = d.path().join("plain");
    let (code, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let sum = summary(&out);
    assert!(sum.get("engine").is_none(), "engine section written for a non-engine: {}", sum["engine"]);
    assert!(sum["instances"]["crank"].get("power_loss").is_none(), "{}", sum["instances"]["crank"]);
    assert!(!out.join("report.md").exists(), "an engine report for a unit that is only named crank");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("Not an engine run"), "report.html is not the time-series page");
    // A failure: no cycle angle, as the scenario declares no cycle.
    let s = write(d.path(), "fail.toml", &lookalike_scenario(&fmu, "error_time = 0.5", ""));
    let out = d.path().join("fail");
    let (code, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    let sum = summary(&out);
    assert!(sum["failure"].get("cycle_angle_deg").is_none(), "{}", sum["failure"]);
    // Declared, the same output is the friction power: z = offset = 7 W at every
    // point (u = 0), so its time mean is 7 exactly.
    let s = write(d.path(), "declared.toml", &lookalike_scenario(&fmu, "", "\n[engine]\npower_loss = [\"*.power_loss\"]\n"));
    let out = d.path().join("declared");
    let (code, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    // (7.000000000000013 measured: the time-weighted sum rounds)
    assert!((summary(&out)["instances"]["crank"]["power_loss"].as_f64().unwrap() - 7.0).abs() < 3e-14);
}

/// No unit called `crank`: the oscillator's mass 1 alone (k = m = 1, f_c = 0,
/// x0 = 1: x1 = cos t, period 2 pi s) settles by the cycles of a phase that is
/// another unit's output, `clock.y = t` (test_faulty with u = 0), of period
/// 2 pi. x1 and v1 repeat exactly every cycle, so adaptive settling ends after
/// its minimum of two cycles (closed form: at phase 4 pi, i.e. t = 4 pi), and
/// one recorded cycle ends the run at t = 6 pi, each at the first step of 0.01 s
/// at or past it.
#[test]
fn settling_by_the_cycles_of_another_variable() {
    let d = tempfile::tempdir().unwrap();
    let text = format!(
        "[simulation]\ncycles = 1\ncycle_variable = \"clock.y\"\ncycle_period = \"2pi\"\nsettle_tolerance = 1e-3\nsettle_signals = [\"osc.x1\", \"osc.v1\"]\n\n[algorithm]\nstep = 0.01\n\n[[unit]]\nname = \"clock\"\nfmu = \"{}\"\n\n[[unit]]\nname = \"osc\"\nfmu = \"{}\"\n[unit.parameters]\nx0 = 1.0\n",
        fmu("test_faulty"),
        fmu("test_osc_mass1")
    );
    let s = write(d.path(), "osc.toml", &text);
    let out = d.path().join("out");
    let (code, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let sum = summary(&out);
    let st = &sum["settling"];
    assert_eq!((st["cycles"].as_u64(), st["converged"].as_bool()), (Some(2), Some(true)), "{st}");
    // The two cycles differ by the sampling (linear interpolation between the
    // 0.01 s points) only: 1.09e-5 measured.
    assert!(st["difference"].as_f64().unwrap() < 3e-5, "{st}");
    let began = sum["recording"]["time"].as_f64().unwrap();
    assert!((4.0 * PI..4.0 * PI + 0.0101).contains(&began), "recording began at {began}");
    assert!((sum["recording"]["settling_cycles"].as_f64().unwrap() - 2.0).abs() < 0.01 / (2.0 * PI) + 1e-9, "{}", sum["recording"]);
    let end = sum["stop_time"].as_f64().unwrap();
    assert!((6.0 * PI..6.0 * PI + 0.0101).contains(&end), "ended at {end}");
    // The recorded cycle is the oscillator's: x1 = cos t within RK4's error (4.2e-15 measured).
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let ix = header.iter().position(|c| *c == "osc.x1").unwrap();
    let worst = csv.lines().skip(1).map(|l| {
        let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
        (f[ix] - f[0].cos()).abs()
    });
    assert!(worst.fold(0.0, f64::max) < 1.5e-14);
}

/// Every key's error names the file and the line, with exit 2, before anything runs.
#[test]
fn bad_cycle_and_engine_keys_name_file_and_line() {
    let d = tempfile::tempdir().unwrap();
    let lookalike = crank_lookalike(d.path());
    let faulty = fmu("test_faulty");
    let base = |sim: &str, engine: &str, unit: &str| format!("[simulation]\n{sim}\n\n[algorithm]\nstep = 0.01\n\n[[unit]]\nname = \"f\"\nfmu = \"{unit}\"\n{engine}");
    let cases = [
        // (scenario, line, what the message says)
        (base("cycles = 1", "", &faulty), 1, "`cycles` needs `cycle_variable`"),
        (base("cycles = 1\ncycle_variable = \"f.y\"", "", &faulty), 1, "needs `cycle_period`"),
        (base("cycles = 1\ncycle_variable = \"f.y\"\ncycle_period = \"4 rad\"", "", &faulty), 4, "cycle_period = \"4 rad\""),
        (base("stop_time = 1\ncycle_variable = \"f.nothing\"\ncycle_period = 2.0", "", &faulty), 1, "no Real variable `nothing`"),
        (base("stop_time = 1", "\n[engine]\ncrank = \"crank\"\n", &faulty), 11, "[engine] crank: no unit `crank`"),
        (base("stop_time = 1", "\n[engine]\ncrank = \"f\"\n", &faulty), 11, "has no Real output `theta`"),
        (base("stop_time = 1", "\n[engine]\ncrank = \"f\"\n\n[output]\nrecord = [\"f.power_loss\"]\n", &lookalike), 11, "`f.theta` is not recorded"),
        (base("stop_time = 1", "\n[engine]\npower_loss = [\"*.friction\"]\n", &faulty), 11, "matches no Real output"),
        (base("stop_time = 1", "\n[engine]\npower_loss = [\"f.y\", \"f.z\"]\n", &faulty), 11, "two power-loss outputs"),
        (base("stop_time = 1", "\n[engine]\ncrank = \"f\"\nstrokes = 4\n", &lookalike), 13, "strokes"),
    ];
    for (k, (text, line, needle)) in cases.iter().enumerate() {
        let s = write(d.path(), &format!("bad{k}.toml"), text);
        for cmd in ["check", "run"] {
            let out = d.path().join(format!("out{k}"));
            let (code, _, err) = cli(&[cmd, &s, "--out", out.to_str().unwrap()][..if cmd == "check" { 2 } else { 4 }]);
            assert_eq!(code, 2, "{cmd} case {k}: {err}");
            assert!(err.contains(&format!("{s}:{line}:")) && err.contains(needle), "{cmd} case {k}: expected `{s}:{line}:` and `{needle}` in: {err}");
        }
    }
}

/// The cycle keys and `[engine]` survive `export-ssp`: the archive runs the
/// same settled cycle, with the same power-loss mean, bit for bit.
#[test]
fn cycle_and_engine_keys_survive_the_ssp_round_trip() {
    let d = tempfile::tempdir().unwrap();
    let text = format!(
        "[simulation]\ncycles = 1\nsettle_cycles = 1\ncycle_variable = \"f.y\"\ncycle_period = 0.25\n\n[algorithm]\nstep = 0.01\n\n[engine]\npower_loss = [\"f.z\"]\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\noffset = 3.0\n",
        fmu("test_faulty")
    );
    let s = write(d.path(), "s.toml", &text);
    let ssp = d.path().join("s.ssp");
    let (code, _, err) = cli(&["export-ssp", &s, "--out", ssp.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (a, b) = (d.path().join("toml"), d.path().join("ssp"));
    for (scenario, out) in [(s.as_str(), &a), (ssp.to_str().unwrap(), &b)] {
        let (code, _, err) = cli(&["run", scenario, "--out", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{scenario}: {err}");
    }
    let (sa, sb) = (summary(&a), summary(&b));
    // y = t: one settling cycle of 0.25, then one recorded: from t = 0.25 to 0.5;
    // z = offset = 3 at every point, its mean 3 exactly.
    for sum in [&sa, &sb] {
        let mean = sum["instances"]["f"]["power_loss"].as_f64();
        assert!(mean.is_some_and(|m| (m - 3.0).abs() < 3e-14), "{}", sum["instances"]);
        let (began, end) = (sum["recording"]["time"].as_f64().unwrap(), sum["stop_time"].as_f64().unwrap());
        assert!((0.25..0.2601).contains(&began) && (0.5..0.5101).contains(&end), "{began} {end}");
    }
    let csv = |p: &Path| std::fs::read_to_string(p.join("results.csv")).unwrap();
    assert_eq!(csv(&a), csv(&b));
}
