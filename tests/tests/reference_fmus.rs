//! The Modelica Association's Reference FMUs (FMI 2.0, co-simulation; BSD-2)
//! as a test suite: every one run by `cosim` alone and connected to a
//! Feedthrough FMU, compared with fmpy at the same fixed step. The FMUs make
//! the same calls in both (`fmi2DoStep` of the same steps from the same start
//! values), so the results must be bit-identical; the extraction cache is a
//! folder with `%`, a space and `#` in its name (the resource location is a
//! percent-encoded URI, which the Resource FMU decodes).
//!
//! The FMUs are built by `.ci/run` (cmake) into a folder it exports as
//! `COSIM_REFERENCE_FMUS`; without it these tests fail, saying so (they never
//! pass having run nothing). Clocks is FMI 3.0 only, so not here.

use e2e_tests::reference::{self, header, same_bits};
use e2e_tests::{cosim_bin, python, Table};
use std::path::{Path, PathBuf};
use std::process::Command;

/// (model, stop time, fixed step): a few events each (bounces, stair steps).
const MODELS: [(&str, f64, f64); 6] = [
    ("BouncingBall", 3.0, 0.01),
    ("Dahlquist", 10.0, 0.1),
    ("Feedthrough", 2.0, 0.1),
    ("Resource", 1.0, 0.1),
    ("Stair", 10.0, 0.2),
    ("VanDerPol", 20.0, 0.05),
];

/// The folder with the built Reference FMUs (`COSIM_REFERENCE_FMUS`).
fn reference_fmus() -> PathBuf {
    let Some(dir) = std::env::var_os("COSIM_REFERENCE_FMUS").map(PathBuf::from) else {
        panic!(
            "COSIM_REFERENCE_FMUS is not set: it names the folder of the Reference FMUs built for FMI 2.0 \
             (`.ci/run` builds them with cmake and sets it; by hand: `.ci/build-reference-fmus <Reference-FMUs sources> target/reference-fmus` \
             and `export COSIM_REFERENCE_FMUS=$PWD/target/reference-fmus`)"
        )
    };
    for (m, _, _) in MODELS {
        let f = dir.join(format!("{m}.fmu"));
        assert!(f.is_file(), "COSIM_REFERENCE_FMUS={}: no {m}.fmu there", dir.display());
    }
    dir
}

fn fmu(name: &str) -> PathBuf {
    reference_fmus().join(format!("{name}.fmu"))
}

/// A fresh extraction cache whose name needs percent-encoding in a URI.
fn awkward_cache(dir: &Path) -> PathBuf {
    let c = dir.join("cache %41 dir#1");
    std::fs::create_dir_all(&c).unwrap();
    c
}

/// `cosim run` of `scenario` (text) in `dir` with the extraction cache `cache`;
/// the results and the summary (the log in `summary["log"]`).
fn run_cosim(dir: &Path, name: &str, scenario: &str, cache: &Path) -> (Table, serde_json::Value) {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, scenario).unwrap();
    let out = dir.join(format!("{name}_out"));
    let run = Command::new(cosim_bin()).arg("run").arg(&path).arg("--out").arg(&out).env("COSIM_CACHE_DIR", cache).output().unwrap();
    let log = format!("{}{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    assert_eq!(run.status.code(), Some(0), "{name}: {log}");
    let mut summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    summary["log"] = serde_json::json!(log);
    (Table::read(&out.join("results.csv")), summary)
}

/// fmpy's co-simulation of `model` alone at the fixed step `h` (its default outputs).
fn run_fmpy(py: &Path, dir: &Path, model: &str, stop: f64, h: f64) -> Table {
    reference::fmpy_alone(py, dir, model, &fmu(model), stop, h)
}

fn unit(name: &str, model: &str) -> String {
    reference::unit(name, &fmu(model))
}

#[test]
fn every_reference_fmu_alone_equals_fmpy_bit_for_bit() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    let cache = awkward_cache(dir.path());
    for (model, stop, h) in MODELS {
        let theirs = run_fmpy(&py, dir.path(), model, stop, h);
        let (ours, _) = run_cosim(dir.path(), model, &(header(stop, h) + &unit("u", model)), &cache);
        same_bits(model, &ours, "time", &theirs, "time");
        // fmpy records every output but Strings; we record every output.
        for c in theirs.columns.iter().skip(1) {
            same_bits(model, &ours, &format!("u.{c}"), &theirs, c);
        }
        let n_outputs = ours.columns.len() - 1;
        let strings = if model == "Feedthrough" { 1 } else { 0 };
        assert_eq!(n_outputs, theirs.columns.len() - 1 + strings, "{model}: {:?} against fmpy's {:?}", ours.columns, theirs.columns);
    }
    // Stair asks to stop at t = 9 s without a message; the master says what happened.
    let (_, sum) = run_cosim(dir.path(), "stair", &(header(10.0, 0.2) + &unit("u", "Stair")), &cache);
    let log = sum["log"].as_str().unwrap();
    assert!(log.contains("stopped by `u`: fmi2DoStep from t = 8.8 s returned fmi2Discard with fmi2Terminated (the unit logged no reason)"), "{log}");
    assert_eq!(sum["stop_time"], 9.0);
    // What the Resource FMU read from resources/y.txt through the encoded URI: 'a' = 97.
    let (ours, _) = run_cosim(dir.path(), "resource", &(header(1.0, 0.5) + &unit("u", "Resource")), &cache);
    assert!(ours.col("u.y").iter().all(|&y| y == 97.0), "{:?}", ours.col("u.y"));
    // Feedthrough's String output is its input's start value, quoted in results.csv.
    let (ours, _) = run_cosim(dir.path(), "ft", &(header(1.0, 0.5) + &unit("u", "Feedthrough")), &cache);
    assert!(ours.text_col("u.String_output").iter().all(|s| s == "Set me!"));
}

/// Each Reference FMU's outputs through a Feedthrough FMU (connected to the
/// input of the same type): the Feedthrough's outputs equal fmpy's outputs of
/// the FMU alone, bit for bit (Jacobi: the Feedthrough gets each value at the
/// communication point it was computed, and passes it on unchanged).
#[test]
fn every_reference_fmu_through_a_feedthrough_equals_fmpy() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    let cache = awkward_cache(dir.path());
    // (model, its output, the Feedthrough input of the same type, the Feedthrough output)
    let links: [(&str, &[(&str, &str, &str)]); 6] = [
        ("BouncingBall", &[("h", "Float64_continuous_input", "Float64_continuous_output"), ("v", "Float64_discrete_input", "Float64_discrete_output")]),
        ("Dahlquist", &[("x", "Float64_continuous_input", "Float64_continuous_output")]),
        ("Feedthrough", &[
            ("Float64_continuous_output", "Float64_continuous_input", "Float64_continuous_output"),
            ("Float64_discrete_output", "Float64_discrete_input", "Float64_discrete_output"),
            ("Int32_output", "Int32_input", "Int32_output"),
            ("Boolean_output", "Boolean_input", "Boolean_output"),
            ("Enumeration_output", "Enumeration_input", "Enumeration_output"),
        ]),
        ("Resource", &[("y", "Int32_input", "Int32_output")]),
        ("Stair", &[("counter", "Int32_input", "Int32_output")]),
        ("VanDerPol", &[("x0", "Float64_continuous_input", "Float64_continuous_output"), ("x1", "Float64_discrete_input", "Float64_discrete_output")]),
    ];
    for (model, pairs) in links {
        let (_, stop, h) = MODELS.iter().copied().find(|m| m.0 == model).unwrap();
        let theirs = run_fmpy(&py, dir.path(), model, stop, h);
        let mut s = header(stop, h) + &unit("src", model) + &unit("ft", "Feedthrough");
        // The source Feedthrough: inputs of every type set, so its outputs are not all zero.
        if model == "Feedthrough" {
            s = s.replace(
                "\n[[unit]]\nname = \"ft\"",
                "[unit.parameters]\nFloat64_continuous_input = 1.25\nFloat64_discrete_input = -3.5\nInt32_input = 42\nBoolean_input = true\nString_input = 'a \"quoted\", text'\nEnumeration_input = \"Option 2\"\n\n[[unit]]\nname = \"ft\"",
            );
            s += "\n[[connection]]\nfrom = \"src.String_output\"\nto = \"ft.String_input\"\n";
        }
        for (out, input, _) in pairs {
            s += &format!("\n[[connection]]\nfrom = \"src.{out}\"\nto = \"ft.{input}\"\n");
        }
        let (ours, _) = run_cosim(dir.path(), &format!("{model}_ft"), &s, &cache);
        if model == "Feedthrough" {
            let expect: [(&str, f64); 5] = [
                ("Float64_continuous_output", 1.25),
                ("Float64_discrete_output", -3.5),
                ("Int32_output", 42.0),
                ("Boolean_output", 1.0),
                ("Enumeration_output", 2.0),
            ];
            for (c, x) in expect {
                assert!(ours.col(&format!("ft.{c}")).iter().all(|&y| y == x), "ft.{c}: {:?}", ours.col(&format!("ft.{c}")));
            }
            assert!(ours.text_col("ft.String_output").iter().all(|t| t == "a \"quoted\", text"));
            continue;
        }
        for (out, _, ft_out) in pairs {
            same_bits(model, &ours, &format!("src.{out}"), &theirs, out);
            same_bits(model, &ours, &format!("ft.{ft_out}"), &theirs, out);
        }
    }
}

/// A connection of mismatched types between Reference FMUs is exit 2, naming
/// both; so is a parameter outside its min/max or an Enumeration value that is no item.
#[test]
fn mistyped_reference_fmu_connections_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let ball = dir.path().join("ball.toml");
    std::fs::write(&ball, header(1.0, 0.1) + &unit("u", "BouncingBall") + &unit("ft", "Feedthrough")).unwrap();
    for (set, needle) in [
        ("u.e=0.2", "--set: `u.e` = 0.2 is outside its declared range [0.5, 1]"),
        ("ft.Enumeration_input=3", "--set: `ft.Enumeration_input` is an Enumeration of type `Option`: 3 is none of its items (Option 1 = 1, Option 2 = 2)"),
    ] {
        let run = Command::new(cosim_bin()).arg("check").arg(&ball).args(["--set", set]).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{err}");
        assert!(err.contains(needle), "{err}");
    }
    for (from, to, needle) in [
        ("src.counter", "ft.Float64_continuous_input", "`src.counter` is Integer but `ft.Float64_continuous_input` is Real"),
        ("src.counter", "ft.Enumeration_input", "`src.counter` is Integer but `ft.Enumeration_input` is Enumeration `Option`"),
        ("src.counter", "ft.Boolean_input", "`src.counter` is Integer but `ft.Boolean_input` is Boolean"),
    ] {
        let s = header(1.0, 0.1) + &unit("src", "Stair") + &unit("ft", "Feedthrough") + &format!("\n[[connection]]\nfrom = \"{from}\"\nto = \"{to}\"\n");
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, s).unwrap();
        let run = Command::new(cosim_bin()).arg("check").arg(&path).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{err}");
        assert!(err.contains(needle), "{err}");
    }
}

/// The times at which the column `v` turns from falling to rising (the bounces), by result row.
fn bounce_times_of(t: &Table, v: &str) -> Vec<f64> {
    let (time, v) = (t.col("time"), t.col(v));
    (1..v.len()).filter(|&k| v[k - 1] <= 0.0 && v[k] > 0.0).map(|k| time[k]).collect()
}

/// BouncingBall's height through a Feedthrough under error control at rtol
/// 1e-4. Its co-simulation advances in whole internal steps of 1 ms (the
/// Reference FMUs' `FIXED_SOLVER_STEP`), so `h` is a staircase with a jump every
/// millisecond besides the bounces: a defect no smaller step reduces. The jumps
/// are located to `jump_resolution` (default step / 10 = 1 ms), accepted and the
/// extrapolation restarted there: no step is forced at `min_step`, the bounce
/// times are those of the FMU's own 1 ms resolution (fmpy's run at a fixed 1 ms step) to
/// 1e-3 s, in at most 3x the macro steps of the fixed-step run that gives them.
/// (The reference count is that of the 1 ms run: a 2 ms step puts some bounces
/// 1.0 ms late, at the limit; 5 ms and 10 ms miss it.) Stepping over the jumps at
/// `min_step` instead (`on_jump = "min_step"`, the former behaviour) fails.
#[test]
fn bouncing_ball_jumps_under_error_control_are_located_and_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let cache = awkward_cache(dir.path());
    let connections = "\n[[connection]]\nfrom = \"ball.h\"\nto = \"ft.Float64_continuous_input\"\n\n[[connection]]\nfrom = \"ball.v\"\nto = \"ft.Float64_discrete_input\"\n";
    let units = unit("ball", "BouncingBall") + &unit("ft", "Feedthrough") + connections;
    let scenario = |algorithm: &str| format!("[simulation]\nstop_time = 3.0\n\n[algorithm]\n{algorithm}\n{units}");
    // The reference: fmpy's run of BouncingBall alone at a fixed 1 ms step (an
    // independent importer; the FMU's own 1 ms internal step). Our fixed 1 ms run
    // gives the cost to compare with.
    let py = python();
    let bounces = bounce_times_of(&run_fmpy(&py, dir.path(), "BouncingBall", 3.0, 1e-3), "v");
    assert_eq!(bounces.len(), 11, "{bounces:?}");
    let (_, fixed) = run_cosim(dir.path(), "fixed", &scenario("step = 1e-3"), &cache);
    // The first bounce: h = 1 m falling at g = 9.81 m/s^2 reaches 0 after
    // sqrt(2 / 9.81) = 0.4515 s, seen at the next millisecond of the FMU's
    // explicit Euler (which lands a little later, 0.453 s).
    assert!((bounces[0] - 0.4515).abs() < 2e-3, "{bounces:?}");
    let fixed_steps = fixed["macro_steps"].as_u64().unwrap();
    assert_eq!(fixed_steps, 3000);
    let (ours, sum) = run_cosim(dir.path(), "controlled", &scenario("step = 0.01\nrtol = 1e-4\nextrapolation = 2"), &cache);
    let log = &sum["log"];
    let found = bounce_times_of(&ours, "ball.v");
    assert_eq!(found.len(), bounces.len(), "{found:?} vs {bounces:?}");
    for (a, b) in found.iter().zip(&bounces) {
        assert!((a - b).abs() <= 1e-3, "bounce at {a} s, the FMU's at {b} s");
    }
    let steps = sum["macro_steps"].as_u64().unwrap();
    eprintln!("controlled: {steps} macro steps, {} rejected, {} carried a jump; fixed 1 ms: {fixed_steps}", sum["rejected_steps"], sum["jump_steps"]);
    assert!(steps <= 3 * fixed_steps, "{steps} macro steps vs {fixed_steps} fixed: {log}");
    assert_eq!(sum["forced_steps"], 0, "{log}");
    assert!(sum["jump_steps"].as_u64().unwrap() > 0);
    assert_eq!(sum["jumps"][0]["signal"], "ball.h -> ft.Float64_continuous_input", "{}", sum["jumps"]);
    // The former behaviour: every stair goes to min_step, and the run gives up.
    let path = dir.path().join("min_step.toml");
    std::fs::write(&path, scenario("step = 0.01\nrtol = 1e-4\nextrapolation = 2\non_jump = \"min_step\"")).unwrap();
    let out = dir.path().join("min_step_out");
    let run = Command::new(cosim_bin()).arg("run").arg(&path).arg("--out").arg(&out).env("COSIM_CACHE_DIR", &cache).output().unwrap();
    assert_eq!(run.status.code(), Some(1), "{}", String::from_utf8_lossy(&run.stderr));
    let old: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(old["forced_steps"].as_u64().unwrap() > 100, "{}", old["forced_steps"]);
}
