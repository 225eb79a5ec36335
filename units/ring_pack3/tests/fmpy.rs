//! The three-ring pack FMU in fmpy: validation, state round trip (the gas
//! state must continue bit-identically), two instances, and an fmpy
//! simulation whose recorded masses close the pack's mass balance.

use e2e_tests::{fmpy_tool, fmu, python, standard_fmpy_checks, Table};

#[test]
fn passes_fmpy_validation_state_roundtrip_and_two_instances() {
    standard_fmpy_checks("ring_pack3", 1e-4, 10, &[("u", 6.0), ("s", 0.04), ("p_gas", 30e5)]);
}

#[test]
fn fmpy_simulation_fills_the_lands_and_conserves_mass() {
    // 30 bar held in the cylinder for 5 ms: the second land fills (through the top
    // gap) and the third land less; what entered the pack is what left it into the
    // crankcase plus what the lands and grooves hold (to the Newton tolerance).
    let py = python();
    let fmu = fmu("ring_pack3");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let cols = "p_land2,p_land3,mass_in,mass_blowby,gas_mass,friction,top_friction,second_friction,oil_friction,top_power_loss,second_power_loss,oil_power_loss,blowby";
    fmpy_tool(
        &py,
        &["simulate", fmu.to_str().unwrap(), "--stop", "0.005", "--step", "1e-4", "--out", out.to_str().unwrap(), "--output", cols, "--start", "p_gas=3e6", "--start", "u=-6.0", "--start", "s=0.03"],
    );
    let t = Table::read(&out);
    assert!(t.rows.len() > 40);
    let last = t.rows.len() - 1;
    let (p2, p3) = (t.col("p_land2")[last], t.col("p_land3")[last]);
    assert!(p2 > 1.5e5 && p3 > 1.01325e5 && p3 < p2, "{p2} {p3}");
    let m0 = t.col("gas_mass")[0];
    let (m_in, m_out, m) = (t.col("mass_in")[last], t.col("mass_blowby")[last], t.col("gas_mass")[last]);
    assert!(m_in > 0.0 && ((m_in - m_out - (m - m0)) / m_in).abs() < 1e-8, "in {m_in} out {m_out} held {}", m - m0);
    // Each ring's friction power is its friction force times the sliding speed,
    // u = -6 m/s as set above (the oil ring's two lands in both).
    for r in ["top", "second", "oil"] {
        let (f, p) = (t.col(&format!("{r}_friction"))[last], t.col(&format!("{r}_power_loss"))[last]);
        assert!(f > 0.0, "{r}: moving down, friction on the piston points up: {f} N");
        assert!((p - f * 6.0).abs() <= 1e-12 * p, "{r}: power {p} W, friction x speed {} W", f * 6.0);
    }
}
