//! A scenario as data: built in code it runs as its TOML file does (the same
//! `results.csv` bytes), it exports to SSP and runs from the archive, and an
//! SSP system read back from its TOML is the scenario the archive gave.

mod common;
use common::*;
use cosim::scenario::{AlgorithmKeys, Scenario, UnitDecl};
use cosim::system::System;
use std::path::Path;

/// The split two-mass oscillator (`common::oscillator`) built in code:
/// 4 s, fixed step 0.01 s, linear extrapolation.
fn oscillator_in_code(dir: &Path) -> Scenario {
    Scenario::builder(dir)
        .file(dir.join("oscillator.toml"))
        .stop_time(4.0)
        .algorithm(AlgorithmKeys { kind: Some(cosim::scenario::Kind::Jacobi), extrapolation: Some(1), step: Some(0.01), ..Default::default() })
        .unit(UnitDecl::new("m1", fmu("test_osc_mass1")).set("x0", 1.0))
        .unit(UnitDecl::new("m2", fmu("test_osc_mass2")).set("x0", 0.0))
        .connect("m1.x1", "m2.x1")
        .connect("m1.v1", "m2.v1")
        .connect("m2.f_c", "m1.f_c")
        .record(["m1.x1", "m2.x2"])
        .build()
        .unwrap_or_else(|e| panic!("{e}"))
}

/// `results.csv` of a run of `scenario` into `out`.
fn results(scenario: Scenario, out: &Path) -> String {
    let sys = System::build(scenario).unwrap_or_else(|e| panic!("{e}"));
    let r = cosim::run::run(&sys, cosim::run::RunOptions::new(out)).unwrap();
    assert_eq!(r.exit_code(), 0, "{}", r.summary);
    std::fs::read_to_string(out.join("results.csv")).unwrap()
}

/// Largest deviation of the recorded (m1.x1, m2.x2) from the oscillator's
/// closed-form normal-mode solution (`common::exact`).
fn error_against_exact(csv: &str) -> f64 {
    csv.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            let (a, b) = exact(v[0]);
            (v[1] - a).abs().max((v[2] - b).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_scenario_built_in_code_runs_as_its_toml_file() {
    let d = tempfile::tempdir().unwrap();
    let built = results(oscillator_in_code(d.path()), &d.path().join("built"));
    let toml = d.path().join("oscillator.toml");
    std::fs::write(&toml, oscillator(4.0, "kind = \"jacobi\"\nextrapolation = 1\nstep = 0.01", "", "", "")).unwrap();
    let read = Scenario::load(&toml).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(read, oscillator_in_code(d.path()), "the file reads to the scenario built in code");
    let from_file = results(read, &d.path().join("file"));
    assert_eq!(built, from_file, "results.csv differ");
    // 4 s / 0.01 s + 1 rows and the header.
    assert_eq!(built.lines().count(), 402);
    // Against the closed form (`common::exact`): second order in h = 0.01
    // for linear extrapolation (oscillator.rs); measured 1.05e-4, bound 3x that.
    let e = error_against_exact(&built);
    eprintln!("max error against the exact solution: {e:e}");
    assert!(e < 3.2e-4, "max error {e:e} against the exact solution");
}

/// A scenario built in code (no file on disk) exports to SSP with its
/// settings, runs from the archive bit-identically, and the scenario read from
/// the archive written back to TOML reads to the same scenario.
#[test]
fn a_scenario_built_in_code_exports_to_ssp_and_runs() {
    let d = tempfile::tempdir().unwrap();
    let scenario = oscillator_in_code(d.path());
    assert!(!scenario.file.exists(), "built in code, no file");
    let ssp = d.path().join("oscillator.ssp");
    cosim::ssp::export(&scenario, &ssp).unwrap();
    let loaded = cosim::ssp::load(&ssp, None).unwrap_or_else(|e| panic!("{e}"));
    // The settings set in code came with the archive (step 0.01 s, extrapolation 1, the record list).
    assert_eq!((loaded.algorithm.step, loaded.algorithm.extrapolation), (0.01, 1));
    assert_eq!(loaded.record, scenario.record);
    let built = results(scenario, &d.path().join("built"));
    let archived = results(loaded.clone(), &d.path().join("ssp"));
    assert_eq!(built, archived, "results.csv of the archive differ");
    // The SSP scenario as TOML, beside its extracted FMUs: the same scenario
    // (the file it names aside: the archive, then the TOML file).
    let toml = loaded.dir.join("oscillator.toml");
    let mut back = Scenario::parse(&loaded.to_toml(), &toml).unwrap_or_else(|e| panic!("{e}\n{}", loaded.to_toml()));
    assert_eq!(back.file, toml);
    back.file = loaded.file.clone();
    assert_eq!(back, loaded, "{}", loaded.to_toml());
}

/// The oscillator built in code, exported to `dir/oscillator.ssp` and unpacked
/// into `dir/unpacked`: the folder and its `SystemStructure.ssd`, to be edited.
fn exported_and_unpacked(dir: &std::path::Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let ssp = dir.join("oscillator.ssp");
    cosim::ssp::export(&oscillator_in_code(dir), &ssp).unwrap();
    let unpacked = dir.join("unpacked");
    zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap()).unwrap().extract(&unpacked).unwrap();
    let ssd = unpacked.join("SystemStructure.ssd");
    (unpacked, ssd)
}

/// An SSP system whose parameter is bound twice (in the component's `.ssv`
/// and on the system) is refused naming the second binding's file and line,
/// as the rule for settings does for any scenario.
#[test]
fn a_parameter_bound_twice_in_an_ssp_names_both_bindings() {
    let d = tempfile::tempdir().unwrap();
    let (unpacked, ssd) = exported_and_unpacked(d.path());
    let text = std::fs::read_to_string(&ssd).unwrap();
    let system_binding = r#"<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="again"><ssv:Parameters><ssv:Parameter name="m1.x0"><ssv:Real value="2.0"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
  </ssd:System>"#;
    std::fs::write(&ssd, text.replace("  </ssd:System>", system_binding)).unwrap();
    let e = cosim::ssp::load(&unpacked, None).unwrap_err();
    assert!(e.message.contains("unit `m1`: `x0` is set twice (also at ") && e.message.contains("resources/m1.ssv:"), "{e}");
    assert!(e.to_string().starts_with(&format!("{}:", ssd.display())), "{e}");
}

/// A bad run setting of an SSP system is refused at its own line: in our
/// annotation, the SSD line the key is on (the annotation's TOML lines are
/// the SSD's, counted here in the SSD text), in a sidecar, the sidecar's line.
#[test]
fn a_bad_ssp_setting_names_its_line_in_the_ssd_or_the_sidecar() {
    let d = tempfile::tempdir().unwrap();
    let (unpacked, ssd) = exported_and_unpacked(d.path());
    let text = std::fs::read_to_string(&ssd).unwrap().replace("extrapolation = 1", "extrapolation = 5");
    std::fs::write(&ssd, &text).unwrap();
    let table_line = 1 + text.lines().position(|l| l.contains("[algorithm]")).expect("the annotation has [algorithm]");
    let e = cosim::ssp::load(&unpacked, None).unwrap_err();
    assert_eq!((e.file.as_path(), e.line), (ssd.as_path(), Some(table_line)), "{e}");
    assert!(e.message.contains("extrapolation order 5: expected 0, 1 or 2"), "{e}");
    // The sidecar replaces the annotation's [algorithm]; its error is its own, at line 3.
    let side = d.path().join("side.toml");
    std::fs::write(&side, "[simulation]\nstop_time = 1.0\n[algorithm]\nstep = -1.0\n").unwrap();
    let e = cosim::ssp::load(&unpacked, Some(&side)).unwrap_err();
    assert_eq!((e.file.as_path(), e.line), (side.as_path(), Some(3)), "{e}");
    assert!(e.message.contains("`step` must be a positive number, got -1"), "{e}");
}
