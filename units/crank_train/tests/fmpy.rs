//! The crank-train FMU in fmpy, the independent FMI peer: validation, state
//! round trip (get/set and serialize, bit-identical), two instances, and
//! fmpy's simulation against the Rust physics stepped directly.

use crank_train::physics::model::{LoadPath, Linearisation, Loads, N_LOADS};
use crank_train::physics::sim::CrankTrain;
use crank_train::{params_from_store, CrankTrainUnit, INPUTS, F_GAS, GUIDE_DAMPING, GUIDE_STIFFNESS, SUPPORT_DAMPING, SUPPORT_STIFFNESS};
use e2e_tests::{fmpy_tool, fmu, python, standard_fmpy_checks, write_input, Table};
use fmu_export::{Ctx, Store, Unit};

/// Floating crank on linear test supports and the piston on linear lateral
/// guides: well posed without any tribology unit, every degree of freedom moves.
const FLOATING: [(&str, f64); 4] = [("support_stiffness", 1e8), ("support_damping", 1e4), ("guide_stiffness", 1e6), ("guide_damping", 1e2)];

#[test]
fn passes_fmpy_validation_state_roundtrip_and_two_instances() {
    // 0.1 deg of crank at 1800 rpm per step; also one interface-Jacobian pair
    // so the linearised path goes through the state round trip
    let mut sets: Vec<(&str, f64)> = FLOATING.to_vec();
    sets.extend([("f_gas", 8e3), ("skirt_f_tt", 30.0), ("mb1_fy", -200.0), ("mb1_fx__d_mb1_x", -5e7), ("mb1_fy__d_mb1_vy", -2e3)]);
    standard_fmpy_checks("crank_train", 0.1f64.to_radians() / 188.5, 40, &sets);
}

#[test]
fn ideal_joints_pass_the_roundtrip_with_boolean_parameters() {
    // booleans reach the FMU as 1.0 -> true through the helper's --set
    standard_fmpy_checks("crank_train", 1e-4, 20, &[("ideal_bearings", 1.0), ("ideal_piston_guide", 1.0), ("f_gas", 5e3)]);
}

#[test]
fn fmpy_simulation_equals_the_rust_physics() {
    let py = python();
    let fmu = fmu("crank_train");
    let dir = tempfile::tempdir().unwrap();
    let (h, steps, f_gas) = (1e-4, 200usize, 8e3);
    // constant gas force over the run
    let rows: Vec<Vec<f64>> = (0..=steps).map(|k| vec![k as f64 * h, f_gas]).collect();
    let input = dir.path().join("in.csv");
    write_input(&input, &["time", "f_gas"], &rows);
    let out = dir.path().join("out.csv");
    let cols = ["theta", "omega", "mb1_x", "mb1_y", "mb2_x", "mb2_y", "piston_e_top", "piston_e_bot", "piston_y", "piston_a", "mb1_rx", "pin_fx"];
    let starts: Vec<String> = FLOATING.iter().map(|(n, v)| format!("{n}={v:?}")).collect();
    let (fmu_s, in_s, out_s) = (fmu.to_str().unwrap(), input.to_str().unwrap(), out.to_str().unwrap());
    let (stop, step) = (format!("{:?}", steps as f64 * h), format!("{h:?}"));
    let joined = cols.join(",");
    let mut args = vec!["simulate", fmu_s, "--stop", &stop, "--step", &step, "--input", in_s, "--out", out_s, "--output", &joined];
    for s in &starts {
        args.extend(["--start", s.as_str()]);
    }
    fmpy_tool(&py, &args);
    let t = Table::read(&out);
    assert!(t.rows.len() > steps, "{} rows", t.rows.len());

    // the same model stepped directly
    let mut store = Store::from_spec(&CrankTrainUnit::spec());
    for (vr, (_, v)) in [SUPPORT_STIFFNESS, SUPPORT_DAMPING, GUIDE_STIFFNESS, GUIDE_DAMPING].into_iter().zip(FLOATING) {
        store.set_real(vr, v);
    }
    store.set_real(F_GAS, f_gas);
    let unit = CrankTrainUnit::new(&store, &mut Ctx::new("direct")).unwrap();
    assert_eq!(unit.sim.params, params_from_store(&store, &Ctx::new("direct")).unwrap());
    let mut sim: CrankTrain = unit.sim;
    let values: [f64; N_LOADS] = INPUTS.map(|vr| store.real(vr));
    let loads = Loads::from_array(&values);
    let times = t.col("time");
    let fm: Vec<Vec<f64>> = cols.iter().map(|c| t.col(c)).collect();
    // differences relative to each column's scale (a value crossing zero has no
    // relative precision of its own); the FMU is a release build and this test a
    // dev build, so the last bits may differ (e.g. `powi` expansion): 1e-12
    let scale: Vec<f64> = fm.iter().map(|c| c.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300)).collect();
    let mut worst = 0.0f64;
    for k in 0..=steps {
        if k > 0 {
            sim.step(h, &LoadPath::held(&values)).unwrap();
        }
        assert!((times[k] - k as f64 * h).abs() < 1e-12, "row {k} at t = {}", times[k]);
        let o = sim.outputs_with(&loads, &Linearisation::default()).unwrap();
        let rust = [o.theta, o.omega, o.mb[0][0], o.mb[0][1], o.mb[1][0], o.mb[1][1], o.piston_e_top, o.piston_e_bot, o.piston_y, o.piston_a, o.reactions.journal[0][0], o.reactions.pin[0]];
        for (j, name) in cols.iter().enumerate() {
            let (a, b) = (fm[j][k], rust[j]);
            let d = (a - b).abs() / scale[j];
            worst = worst.max(d);
            assert!(a == b || d <= 1e-12, "row {k} {name}: fmpy {a:e} vs rust {b:e}");
        }
    }
    // the run must exercise the floating coordinates
    assert!(fm[2].iter().any(|x| x.abs() > 1e-8), "the journals must move");
    eprintln!("fmpy vs rust over {steps} steps: worst relative difference {worst:e}");
}

#[test]
fn flexible_bending_passes_the_fmpy_roundtrip() {
    // the flexible crank (twist and the two bending modes, floating on the test
    // springs) through fmpy's validation, state round trip and two instances
    let mut sets: Vec<(&str, f64)> = FLOATING.to_vec();
    sets.extend([("flexible", 1.0), ("f_gas", 8e3), ("mb1_fy", -200.0)]);
    standard_fmpy_checks("crank_train", 0.1f64.to_radians() / 188.5, 40, &sets);
}

#[test]
fn an_impossible_rod_inertia_fails_instantiation_through_the_fmu() {
    // the audit's values (Table 5.2's 0.045745 kg m^2 about a centre of mass at L/3, above
    // m a b = 0.0260 kg m^2): the FMU refuses them before the first step, naming the parameter
    let py = python();
    let fmu = fmu("crank_train");
    let script = e2e_tests::workspace().join("tests/fmpy_tool.py");
    let out = std::process::Command::new(&py)
        .arg(&script)
        .args(["roundtrip", fmu.to_str().unwrap(), "--step", "1e-4", "--steps", "2", "--set", "conrod_inertia=0.045745", "--set", &format!("conrod_com_from_big_end={:?}", 0.2413 / 3.0)])
        .output()
        .unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(!out.status.success(), "must fail: {text}");
    assert!(!text.contains("ROUNDTRIP IDENTICAL"), "{text}");
    // refused in fmi2EnterInitializationMode (the call cosim maps to exit 2, bad input),
    // the logged message names the FMI parameter and the bound
    assert!(text.contains("fmi2EnterInitializationMode failed"), "{text}");
    assert!(text.contains("parameter `conrod_inertia` = 0.045745: exceeds m a b = 2.600747e-2 kg m^2"), "{text}");
}
