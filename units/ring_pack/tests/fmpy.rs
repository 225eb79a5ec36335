//! The ring-pack FMU in fmpy: validation, state round trip, two instances,
//! and fmpy's simulation (thermal loop on) against the Rust physics called directly.

use e2e_tests::{fmpy_tool, fmu, python, standard_fmpy_checks, write_input, Table};
use ring_pack::physics::{evaluate, RingInputs, RingParams};

#[test]
fn passes_fmpy_validation_state_roundtrip_and_two_instances() {
    standard_fmpy_checks("ring_pack", 1e-4, 10, &[("u", 6.0), ("s", 0.04), ("p_gas", 5e5)]);
}

#[test]
fn fmpy_simulation_equals_the_rust_physics() {
    let py = python();
    let fmu = fmu("ring_pack");
    let dir = tempfile::tempdir().unwrap();
    // Half a revolution of piston motion with a compression-like pressure rise.
    let w = 188.5;
    let rows: Vec<Vec<f64>> = (0..=170)
        .map(|k| {
            let t = k as f64 * 1e-4;
            let (s, c) = (w * t).sin_cos();
            vec![t, 10.5 * s, 0.0556 * (1.0 - c), 1e5 + 2e6 * (1.0 + c) / 2.0]
        })
        .collect();
    let input = dir.path().join("in.csv");
    write_input(&input, &["time", "u", "s", "p_gas"], &rows);
    let out = dir.path().join("out.csv");
    let cols = "u,s,p_gas,friction,h_min,t_contact,viscosity,w_hydro,power_loss";
    fmpy_tool(&py, &["simulate", fmu.to_str().unwrap(), "--stop", "0.017", "--step", "1e-4", "--input", input.to_str().unwrap(), "--out", out.to_str().unwrap(), "--output", cols]);
    let t = Table::read(&out);
    let p = RingParams::default();
    assert!(t.rows.len() > 150);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12);
    for k in 0..t.rows.len() {
        let i = RingInputs { u: t.col("u")[k], s: t.col("s")[k], p_gas: t.col("p_gas")[k], a: 0.0 }; // input a stays at its start 0
        let o = evaluate(&p, &i, None);
        assert!(close(t.col("friction")[k], o.friction), "row {k}: fmpy {} vs rust {}", t.col("friction")[k], o.friction);
        assert!(close(t.col("h_min")[k], o.h_min), "row {k} h_min");
        assert!(close(t.col("t_contact")[k], o.t_contact), "row {k} t_contact");
        assert!(close(t.col("power_loss")[k], o.power_loss), "row {k} power_loss");
    }
}
