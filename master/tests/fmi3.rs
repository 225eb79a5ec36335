//! FMI 3.0 import: our test units exported as FMI 3.0 (`fmu-export --fmi 3`)
//! run in `cosim` bit-identically to their FMI 2.0 builds, alone and mixed
//! with FMI 2.0 units, under fixed step, error control with rollback and
//! `[[coupling]]`; what the import refuses is refused by name.
//!
//! The FMI 2.0 builds declare `canInterpolateInputs`; their FMI 3.0 builds
//! take the same input polynomial by intermediate update (the FMU samples its
//! inputs at t + h/2 and t + h and fits the quadratic), so the two agree to
//! rounding (1e-12 relative at a fixed step, 1e-10 under error control)
//! rather than bit for bit, with the same steps.

mod common;
use common::*;
use cosim::observer::Recorder;

/// Every recorded value bit for bit, and the times.
fn assert_same_bits(what: &str, a: &Recorder, b: &Recorder) {
    assert_close(what, a, b, 0.0);
}

/// Every recorded value within `rel` (relative to the row's largest value, so
/// that a value passing through zero is not held to its own size), the times equal.
fn assert_close(what: &str, a: &Recorder, b: &Recorder, rel: f64) {
    assert_eq!(a.times.len(), b.times.len(), "{what}: {} rows against {}", a.times.len(), b.times.len());
    for ((ta, ra), (tb, rb)) in a.times.iter().zip(&a.rows).zip(b.times.iter().zip(&b.rows)) {
        assert!((ta - tb).abs() <= rel * ta.abs(), "{what}: time {ta} against {tb}");
        let scale = ra.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (x, y) in ra.iter().zip(rb) {
            assert!((x - y).abs() <= rel * scale, "{what}: t = {ta}: {x} against {y}");
        }
    }
}

/// Rounding between an FMI 2.0 unit given input derivatives and its FMI 3.0
/// build sampling the same polynomial: a few ulps per step, over the run.
const ROUNDING: f64 = 1e-12;
/// The same under error control: the step sizes follow the (rounding-perturbed)
/// error estimates, so the differences grow through the controller too.
const ROUNDING_CONTROLLED: f64 = 1e-10;

/// The oscillator scenario with m1 and m2 from the given FMUs.
fn osc(alg: &str, m1: &str, m2: &str, stop: f64) -> String {
    oscillator(stop, alg, "", "", "")
        .replace(&fmu("test_osc_mass1"), m1)
        .replace(&fmu("test_osc_mass2"), m2)
}

/// (FMI 2.0, FMI 3.0) paths of both oscillator units.
fn builds() -> ([String; 2], [String; 2]) {
    ([fmu("test_osc_mass1"), fmu("test_osc_mass2")], [fmu3("test_osc_mass1"), fmu3("test_osc_mass2")])
}

#[test]
fn fmi3_oscillator_equals_fmi2_to_rounding_under_fixed_step_jacobi_and_gauss_seidel() {
    let d = tempfile::tempdir().unwrap();
    let ([a1, a2], [b1, b2]) = builds();
    for alg in ["extrapolation = 2\nstep = 0.01", "kind = \"gauss-seidel\"\nextrapolation = 1\nstep = 0.02"] {
        let sys2 = system(d.path(), &osc(alg, &a1, &a2, 3.0));
        let sys3 = system(d.path(), &osc(alg, &b1, &b2, 3.0));
        assert!(sys3.units.iter().all(|u| u.fmu.md.is_fmi3() && u.can_interpolate));
        let (o2, r2) = run(&sys2, None);
        let (o3, r3) = run(&sys3, None);
        assert_eq!(o2.macro_steps, o3.macro_steps);
        assert!(r3.times.len() > 100);
        assert_close(alg, &r2, &r3, ROUNDING);
        // Mixed: m1 FMI 2.0, m2 FMI 3.0 (and the other way round).
        let (_, rm) = run(&system(d.path(), &osc(alg, &a1, &b2, 3.0)), None);
        assert_close("mixed 2.0/3.0", &r2, &rm, ROUNDING);
        let (_, rm) = run(&system(d.path(), &osc(alg, &b1, &a2, 3.0)), None);
        assert_close("mixed 3.0/2.0", &r2, &rm, ROUNDING);
        // The inputs are interpolated: held inputs (the FMI 2.0 builds without
        // interpolation) give another run.
        let held = [non_interpolating(d.path(), "test_osc_mass1"), non_interpolating(d.path(), "test_osc_mass2")];
        let (_, rh) = run(&system(d.path(), &osc(alg, &held[0], &held[1], 3.0)), None);
        let differs = rh.rows.iter().zip(&r3.rows).any(|(a, b)| a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-8));
        assert!(differs, "{alg}: the FMI 3.0 run equals the held-input run");
    }
    // And the FMI 3.0 run is a real one: it follows the exact solution.
    let (_, r3) = run(&system(d.path(), &osc("extrapolation = 2\nstep = 0.001", &b1, &b2, 3.0)), None);
    assert!(max_error(&r3, exact) < 1e-4, "{}", max_error(&r3, exact));
}

#[test]
fn fmi3_oscillator_under_error_control_with_rollback_equals_fmi2() {
    let d = tempfile::tempdir().unwrap();
    let ([a1, a2], [b1, b2]) = builds();
    let alg = "extrapolation = 2\nstep = 0.5\nrtol = 1e-5\natol = 1e-7";
    let sys3 = system(d.path(), &osc(alg, &b1, &b2, 3.0));
    assert!(sys3.units.iter().all(|u| u.can_roll_back));
    let (o2, r2) = run(&system(d.path(), &osc(alg, &a1, &a2, 3.0)), None);
    let (o3, r3) = run(&sys3, None);
    assert!(o3.rejected_steps > 0, "the test needs rejections");
    assert_eq!((o2.macro_steps, o2.rejected_steps), (o3.macro_steps, o3.rejected_steps));
    assert_close("error control", &r2, &r3, ROUNDING_CONTROLLED);
    // The rejected steps left no trace: the accepted steps alone give the same bits.
    let (o, rp) = run(&sys3, Some(cosim::algorithm::StepMode::Prescribed { steps: r3.steps.clone(), jumps: r3.jumps.clone() }));
    assert_eq!(o.rejected_steps, 0);
    assert_same_bits("prescribed", &r3, &rp);
}

#[test]
fn fmi3_directional_derivatives_serve_coupling_as_fmi2() {
    let d = tempfile::tempdir().unwrap();
    let ([a1, a2], [b1, b2]) = builds();
    // The stiff coupled oscillator of tests/coupling.rs, m2 the force unit.
    let stiff = |m1: &str, m2: &str| {
        format!(
            "{}\n[[coupling]]\nforce = \"m2\"\nmotion = \"m1\"\n",
            oscillator(0.5, "extrapolation = 1\nstep = 0.2\nrtol = 1e-3\n[algorithm.atol_for]\n\"m2.f_c\" = 1e4", "k = 1.0", "m = 1e10\nk = 1e10\nkc = 1e8\ndc = 1e4", "")
                .replace("x0 = 0.0\n", "x0 = 0.01\n")
                .replace("x0 = 1.0\n", "x0 = 0.01\n")
                .replace(&fmu("test_osc_mass1"), m1)
                .replace(&fmu("test_osc_mass2"), m2)
        )
    };
    let sys2 = system(d.path(), &stiff(&a1, &a2));
    let sys3 = system(d.path(), &stiff(&b1, &b2));
    assert_eq!(sys3.couplings.len(), 1);
    let (o2, r2) = run(&sys2, None);
    let mut m = cosim::algorithm::Master::new(&sys3, cosim::run::scenario_mode(&sys3), false).unwrap();
    let mut r3 = Recorder::default();
    let o3 = m.run(&mut [&mut r3]);
    assert!(o3.rejected_steps > 0, "the test needs rejections");
    assert_eq!((o2.macro_steps, o2.rejected_steps), (o3.macro_steps, o3.rejected_steps));
    assert_close("coupling", &r2, &r3, ROUNDING_CONTROLLED);
    let stats = m.call_stats();
    let dd = stats[1].1.count("fmi3GetDirectionalDerivative").unwrap_or(0);
    assert!(dd >= 2 * o3.macro_steps, "{dd} directional derivatives for {} steps", o3.macro_steps);
    assert!(stats[0].1.count("fmi3DoStep").is_some() && stats[1].1.count("fmi3GetFMUState").is_some());
}

/// Two `test_types` units a -> b, every type connected: FMI 3.0, FMI 2.0 and
/// mixed give the same `results.csv`, text for text.
#[test]
fn fmi3_variables_of_every_type_equal_fmi2_in_results_csv() {
    let d = tempfile::tempdir().unwrap();
    let scenario = |fa: &str, fb: &str| {
        let mut s = format!(
            "[simulation]\nstop_time = 1.0\n\n[algorithm]\nstep = 0.25\n\n[[unit]]\nname = \"a\"\nfmu = \"{fa}\"\n[unit.parameters]\nx = 1.5\nn = 4\nb = true\ns = 'say \"hi\", ok'\n\n[[unit]]\nname = \"b\"\nfmu = \"{fb}\"\n"
        );
        for (from, to) in [("a.y", "b.x"), ("a.n_out", "b.n"), ("a.not_b", "b.b"), ("a.text", "b.s")] {
            s.push_str(&format!("\n[[connection]]\nfrom = \"{from}\"\nto = \"{to}\"\n"));
        }
        s + "\n[output]\nrecord = [\"a.*\", \"b.*\"]\n"
    };
    let (f2, f3) = (fmu("test_types"), fmu3("test_types"));
    let mut results = Vec::new();
    for (k, (fa, fb)) in [(&f2, &f2), (&f3, &f3), (&f2, &f3), (&f3, &f2)].into_iter().enumerate() {
        let p = d.path().join(format!("types{k}.toml"));
        std::fs::write(&p, scenario(fa, fb)).unwrap();
        let out = d.path().join(format!("out{k}"));
        let (code, _, err) = cli(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        results.push(std::fs::read_to_string(out.join("results.csv")).unwrap());
    }
    assert!(results[0].lines().nth(1).unwrap().contains(r#""say ""hi"", ok!""#), "{}", results[0]);
    for r in &results[1..] {
        assert_eq!(r, &results[0]);
    }
}

#[test]
fn fmi3_bad_arrays_clocks_and_unknown_versions_are_refused_naming_the_cause() {
    use cosim::fmi::md::{parse, MdError};
    // The Reference FMUs' FMI 3.0 descriptions (fmi-schema/tests/data/fmi3, BSD-2-Clause).
    let data = workspace().join("fmi-schema/tests/data/fmi3");
    let read = |f: &str| std::fs::read_to_string(data.join(f)).unwrap();
    // StateSpace's arrays are read (sized by its structural parameters)...
    let ss = read("StateSpace.xml");
    assert_eq!(parse(&ss).unwrap().array("y").unwrap().shape, vec![3]);
    // ... but not an array sized by a variable that does not exist,
    let bad = ss.replace("<Float64 name=\"y\" valueReference=\"10\" description=\"Output vector\" causality=\"output\">\n            <Dimension valueReference=\"3\"/>", "<Float64 name=\"y\" valueReference=\"10\" description=\"Output vector\" causality=\"output\">\n            <Dimension valueReference=\"77\"/>");
    assert_ne!(bad, ss, "the edit must apply");
    let err = parse(&bad).unwrap_err().to_string();
    assert!(err.contains("array `y`") && err.contains("value reference 77"), "{err}");
    // nor one with a start value count that is not its size.
    let bad = ss.replace("start=\"0 0 0\"", "start=\"0 0\"");
    assert_ne!(bad, ss, "the edit must apply");
    let err = parse(&bad).unwrap_err().to_string();
    assert!(err.contains("array `x0` of 3 elements has 2 start values"), "{err}");
    // Feedthrough: every type is there, none left out (64-bit integers and Binaries included).
    let ft = parse(&read("Feedthrough.xml")).unwrap();
    for v in ["UInt32_input", "Int64_output", "UInt64_input", "Binary_output", "Float32_continuous_input", "Int8_output", "UInt16_input", "Int32_output", "Boolean_input", "String_output", "Enumeration_input"] {
        assert!(ft.find(v).is_some(), "{v}");
    }
    assert!(ft.warnings.is_empty() && ft.left_out.is_empty(), "{:?}", ft.warnings);
    assert_eq!(ft.find("Float32_continuous_input").unwrap().var_type, cosim::fmi::VarType::Real);
    // A clock is refused.
    let clocked = read("Dahlquist.xml").replace("<Float64 name=\"k\"", "<Clock name=\"tick\" valueReference=\"99\" causality=\"input\" variability=\"discrete\" intervalVariability=\"triggered\"/>\n    <Float64 name=\"k\"");
    assert!(clocked.contains("tick"), "the edit must apply");
    let err = parse(&clocked).unwrap_err().to_string();
    assert!(err.contains("`tick`") && err.contains("clocks"), "{err}");
    assert_eq!(parse(&read("Dahlquist.xml").replace("fmiVersion=\"3.0\"", "fmiVersion=\"4.0\"")).unwrap_err(), MdError::Version("4.0".into()));
}

/// Mass 2's FMI 3.0 build unpacked into `d/<label>` with `intermediateUpdate`
/// taken off the inputs `names`.
fn without_intermediate_update(d: &std::path::Path, label: &str, names: &[&str]) -> String {
    let dir = d.join(label);
    let file = std::fs::File::open(fmu3("test_osc_mass2")).unwrap();
    zip::ZipArchive::new(file).unwrap().extract(&dir).unwrap();
    let p = dir.join("modelDescription.xml");
    let mut x = std::fs::read_to_string(&p).unwrap();
    for name in names {
        let s = x.find(&format!("name=\"{name}\"")).unwrap_or_else(|| panic!("mass 2 has input {name}"));
        let start = x[..s].rfind('<').unwrap();
        let len = x[start..].find('>').unwrap();
        let tag = x[start..start + len].to_string();
        assert!(tag.contains("intermediateUpdate=\"true\""), "{tag}");
        x = format!("{}{}{}", &x[..start], tag.replace(" intermediateUpdate=\"true\"", ""), &x[start + len..]);
    }
    std::fs::write(&p, x).unwrap();
    dir.display().to_string()
}

/// An FMI 3.0 FMU may take some of its continuous inputs by intermediate update
/// and not others (`intermediateUpdate` is per variable): those without get the
/// midpoint value, as an FMI 2.0 unit that cannot interpolate. Mass 2's FMI 3.0
/// build with `intermediateUpdate` taken off one input: the oscillator has no
/// coupling damping (dc = 0), so `v1` does not enter mass 2's dynamics and
/// - without it on `v1`, the run equals the fully interpolated one bit for bit
///   (before the fix its first step failed in the FMU's intermediate update: seen);
/// - without it on `x1`, the run equals the all-midpoint one bit for bit.
///
/// The closed form tells the two apart: interpolated inputs are the more accurate.
#[test]
fn an_fmi3_input_without_intermediate_update_gets_the_midpoint_value() {
    let d = tempfile::tempdir().unwrap();
    let alg = "extrapolation = 2\nstep = 0.01";
    let m1 = fmu3("test_osc_mass1");
    let go = |m2: &str| {
        let (outcome, rec) = run(&system(d.path(), &osc(alg, &m1, m2, 3.0)), None);
        assert!(matches!(outcome.status, cosim::algorithm::Status::Completed), "{:?}", outcome.status);
        rec
    };
    let interpolated = go(&fmu3("test_osc_mass2"));
    let midpoint = go(&without_intermediate_update(d.path(), "midpoint", &["x1", "v1"]));
    assert_same_bits("v1 without intermediate update", &go(&without_intermediate_update(d.path(), "no_v1", &["v1"])), &interpolated);
    assert_same_bits("x1 without intermediate update", &go(&without_intermediate_update(d.path(), "no_x1", &["x1"])), &midpoint);
    let (e_i, e_m) = (max_error(&interpolated, exact), max_error(&midpoint, exact));
    // Measured against common::exact: interpolated 1.32e-6, midpoint 5.36e-6.
    assert!(e_i < 4.0e-6 && e_m < 1.6e-5 && e_i < 0.5 * e_m, "interpolated {e_i:e}, midpoint {e_m:e}");
}

/// An FMI 3.0 Enumeration with an item beyond 32 bits (FMI 3.0 items are
/// Int64): the Reference FMU Feedthrough (BSD-2, `COSIM_REFERENCE_FMUS3`)
/// with `Option 3` = 3000000000 added to its type `Option` in its description.
/// Its Enumeration_input is then carried as a 64-bit integer: set by an item's
/// name it reaches the FMU and comes back through Enumeration_output exactly;
/// the FMU's own C code knows only items 1 and 2, and its refusal of Option 3
/// names the value it got, 3000000000, digit for digit; a value that is no
/// item is exit 2 from `cosim check`, naming the items.
#[test]
fn fmi3_enumeration_items_beyond_32_bits_reach_the_fmu_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let wide = d.join("Feedthrough_wide_enum.fmu");
    fmu_with_description(&reference_fmu_in("COSIM_REFERENCE_FMUS3", "Feedthrough"), &wide, |text| {
        let item = r#"<Item name="Option 2" value="2" description="Second option"/>"#;
        assert!(text.contains(item), "Feedthrough's description changed: no `{item}`");
        text.replace(item, &format!(r#"{item}<Item name="Option 3" value="3000000000"/>"#))
    });
    let scenario = write(
        d,
        "enum.toml",
        &format!(
            "[simulation]\nstop_time = 0.2\n\n[algorithm]\nstep = 0.1\n\n[[unit]]\nname = \"ft\"\nfmu = \"{}\"\n\n[output]\nrecord = [\"ft.Enumeration_output\"]\n",
            wide.display()
        ),
    );
    let out = d.join("two");
    let (code, o, e) = cli(&["run", &scenario, "--out", out.to_str().unwrap(), "--set", "ft.Enumeration_input=\"Option 2\""]);
    assert_eq!(code, 0, "{o}{e}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert!(csv.lines().skip(1).all(|l| l.ends_with(",2")), "{csv}");
    // Option 3 reaches the FMU as 3000000000 (fmi3SetInt64), which refuses it
    // by value when the master sets it before initialization: exit 2, a setting the FMU refused.
    let (code, o, e) = cli(&["run", &scenario, "--out", d.join("three").to_str().unwrap(), "--set", "ft.Enumeration_input=\"Option 3\""]);
    assert_eq!(code, 2, "{o}{e}");
    assert!(e.contains("3000000000 is not a legal value for Enumeration_input"), "{e}");
    // Items are compared exactly: 3000000001 is none (an f64 comparison would not tell 3000000000.5).
    let (code, o, e) = cli(&["check", &scenario, "--set", "ft.Enumeration_input=3000000001"]);
    assert_eq!(code, 2, "{o}{e}");
    assert!(e.contains("3000000001 is none of its items") && e.contains("Option 3 = 3000000000"), "{e}");
}
