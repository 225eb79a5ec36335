//! The combustion FMU in fmpy, the independent FMI peer: validation, state
//! round trip, two instances, and fmpy's simulation against the Rust physics
//! called directly (they must agree to round-off).

use combustion::{CombustionUnit, Source};
use e2e_tests::{fmpy_tool, fmu, python, standard_fmpy_checks, write_input, Table};
use fmu_export::{Ctx, Store, Unit};

#[test]
fn passes_fmpy_validation_state_roundtrip_and_two_instances() {
    standard_fmpy_checks("combustion", 1e-4, 30, &[("theta", 0.3)]);
}

#[test]
fn fmpy_simulation_equals_the_rust_physics() {
    let py = python();
    let fmu = fmu("combustion");
    let dir = tempfile::tempdir().unwrap();
    // A crank-angle ramp at 1800 rpm over one cycle (188.5 rad/s).
    let omega = 1800.0 * std::f64::consts::TAU / 60.0;
    let rows: Vec<Vec<f64>> = (0..=700).map(|k| vec![k as f64 * 1e-4, k as f64 * 1e-4 * omega - 6.0]).collect();
    let input = dir.path().join("in.csv");
    write_input(&input, &["time", "theta"], &rows);
    let out = dir.path().join("out.csv");
    fmpy_tool(
        &py,
        &["simulate", fmu.to_str().unwrap(), "--stop", "0.07", "--step", "1e-4", "--input", input.to_str().unwrap(), "--out", out.to_str().unwrap(), "--output", "theta,p_gas,f_gas"],
    );
    let t = Table::read(&out);
    let unit = CombustionUnit::from_store(&Store::from_spec(&CombustionUnit::spec()), &Ctx::new("direct")).unwrap();
    let (theta, p, f) = (t.col("theta"), t.col("p_gas"), t.col("f_gas"));
    assert!(theta.len() > 600);
    let mut checked = 0;
    for k in 0..theta.len() {
        // fmpy records after each step; outputs were computed from the input it held.
        let (expected, _) = unit.source.evaluate(theta[k]);
        assert!((p[k] - expected).abs() <= 1e-12 * expected.abs(), "row {k}: fmpy {} vs rust {expected}", p[k]);
        assert!((f[k] - (expected - 1.01325e5) * 4.3e-3).abs() <= 1e-9 * f[k].abs().max(1.0));
        checked += 1;
    }
    assert_eq!(checked, theta.len());
    assert!(matches!(unit.source, Source::Model(_)));
}

#[test]
fn a_bad_table_fails_initialization_in_fmpy_with_file_and_line() {
    let py = python();
    let fmu = fmu("combustion");
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("bad.csv");
    std::fs::write(&table, "angle,p\n-360,1e5\n-350,1e5\n-340,x\n").unwrap();
    let out = std::process::Command::new(&py)
        .arg(e2e_tests::workspace().join("tests/fmpy_tool.py"))
        .args(["simulate", fmu.to_str().unwrap(), "--stop", "1e-3", "--step", "1e-4", "--out"])
        .arg(dir.path().join("o.csv"))
        .arg("--start")
        .arg(format!("table_file={}", table.display()))
        .output()
        .unwrap();
    assert!(!out.status.success(), "fmpy should fail on a bad table");
    let all = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(all.contains("bad.csv:4") && all.contains("not a number"), "{all}");
}
