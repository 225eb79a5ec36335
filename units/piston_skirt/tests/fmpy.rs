//! The piston-skirt FMU in fmpy: validation, state round trip, two
//! instances, and fmpy's simulation against the Rust physics called directly.

use e2e_tests::{fmpy_tool, fmu, python, standard_fmpy_checks, write_input, Table};
use piston_skirt::physics::{evaluate, SkirtInputs, SkirtParams};

#[test]
fn passes_fmpy_validation_state_roundtrip_and_two_instances() {
    standard_fmpy_checks("piston_skirt", 1e-4, 20, &[("e_top", 5e-6), ("e_bot", -3e-6), ("u", 8.0), ("s", 0.05)]);
}

#[test]
fn fmpy_simulation_equals_the_rust_physics() {
    let py = python();
    let fmu = fmu("piston_skirt");
    let dir = tempfile::tempdir().unwrap();
    // Piston motion over one revolution at 1800 rpm with a secondary motion inside the 40 um clearance.
    let w = 188.5;
    let rows: Vec<Vec<f64>> = (0..=340)
        .map(|k| {
            let t = k as f64 * 1e-4;
            let (s, c) = (w * t).sin_cos();
            vec![t, 20e-6 * s, -15e-6 * c, 20e-6 * w * c, 15e-6 * w * s, 10.5 * s, 0.0556 * (1.0 - c)]
        })
        .collect();
    let input = dir.path().join("in.csv");
    write_input(&input, &["time", "e_top", "e_bot", "de_top", "de_bot", "u", "s"], &rows);
    let out = dir.path().join("out.csv");
    let cols = "e_top,e_bot,de_top,de_bot,u,s,f_tt,f_ta,f_bt,f_ba,friction,h_tt,power_loss";
    fmpy_tool(&py, &["simulate", fmu.to_str().unwrap(), "--stop", "0.034", "--step", "1e-4", "--input", input.to_str().unwrap(), "--out", out.to_str().unwrap(), "--output", cols]);
    let t = Table::read(&out);
    let p = SkirtParams::default();
    let n = t.rows.len();
    assert!(n > 300);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-9);
    for k in 0..n {
        let i = SkirtInputs { e_top: t.col("e_top")[k], e_bot: t.col("e_bot")[k], de_top: t.col("de_top")[k], de_bot: t.col("de_bot")[k], u: t.col("u")[k], s: t.col("s")[k] };
        let o = evaluate(&p, &i);
        for (j, name) in ["f_tt", "f_ta", "f_bt", "f_ba"].iter().enumerate() {
            assert!(close(t.col(name)[k], o.contacts[j].normal_force), "row {k} {name}: fmpy {} vs rust {}", t.col(name)[k], o.contacts[j].normal_force);
        }
        assert!(close(t.col("friction")[k], o.friction), "row {k} friction");
        assert!(close(t.col("power_loss")[k], o.power_loss), "row {k} power_loss");
    }
}
