//! The Modelica Association's Reference FMUs built for FMI 3.0 (co-simulation;
//! BSD-2) through `cosim`'s FMI 3.0 import: each alone and connected to the
//! FMI 3.0 Feedthrough, compared with fmpy at the same fixed step. Both make
//! the same calls (`fmi3DoStep` of the same steps from the same start values),
//! so the results must be bit-identical.
//!
//! The FMUs are built by `.ci/run` (`.ci/build-reference-fmus SRC OUT 3`) into a
//! folder it exports as `COSIM_REFERENCE_FMUS3`; without it these tests fail,
//! saying so (they never pass having run nothing). StateSpace has arrays sized
//! by structural parameters: its elements are connected, set and recorded one
//! by one (`y[1]`) or whole (`y`). Event mode and early return (`event_mode`,
//! `early_return`) against fmpy's `use_event_mode` and `early_return_allowed`,
//! BouncingBall's bounce times against the closed form. Not here: Clocks
//! (scheduled execution only; refused).

use e2e_tests::reference::{self, header, same_bits};
use e2e_tests::{cosim_bin, fmpy_tool, python, Table};
use std::path::{Path, PathBuf};
use std::process::Command;

/// (model, stop time, fixed step).
const MODELS: [(&str, f64, f64); 7] = [
    // `h_ft` is an <Alias> of `h` (in feet for display): a column of its own, `h`'s values.
    ("BouncingBall", 3.0, 0.01),
    ("Dahlquist", 10.0, 0.1),
    ("Feedthrough", 2.0, 0.1),
    ("Stair", 10.0, 0.2),
    ("VanDerPol", 20.0, 0.05),
    // Reads its output from resources/y.txt (the `fmuResourceLocation` of FMI 3.0).
    ("Resource", 1.0, 0.5),
    // y[1], y[2], y[3]: the array output, one column per element on both sides.
    ("StateSpace", 2.0, 0.1),
];

/// The folder with the FMI 3.0 Reference FMUs (`COSIM_REFERENCE_FMUS3`).
fn reference_fmus() -> PathBuf {
    let Some(dir) = std::env::var_os("COSIM_REFERENCE_FMUS3").map(PathBuf::from) else {
        panic!(
            "COSIM_REFERENCE_FMUS3 is not set: it names the folder of the Reference FMUs built for FMI 3.0 \
             (`.ci/run` builds them with cmake and sets it; by hand: `.ci/build-reference-fmus <Reference-FMUs sources> target/reference-fmus-3 3` \
             and `export COSIM_REFERENCE_FMUS3=$PWD/target/reference-fmus-3`)"
        )
    };
    for (m, ..) in MODELS {
        let f = dir.join(format!("{m}.fmu"));
        assert!(f.is_file(), "COSIM_REFERENCE_FMUS3={}: no {m}.fmu there", dir.display());
    }
    dir
}

fn fmu(name: &str) -> PathBuf {
    reference_fmus().join(format!("{name}.fmu"))
}

/// `cosim run` of `scenario` (text) in `dir`; the results and the run's log.
fn run_cosim(dir: &Path, name: &str, scenario: &str) -> (Table, serde_json::Value, String) {
    run_cosim_with(dir, name, scenario, &[])
}

/// As [`run_cosim`], with more arguments to `cosim run` (`--set`, `--isolate-all`).
fn run_cosim_with(dir: &Path, name: &str, scenario: &str, args: &[&str]) -> (Table, serde_json::Value, String) {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, scenario).unwrap();
    let out = dir.join(format!("{name}_out"));
    let run = Command::new(cosim_bin()).arg("run").arg(&path).arg("--out").arg(&out).args(args).env("COSIM_CACHE_DIR", dir.join("cache")).output().unwrap();
    let log = format!("{}{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    assert_eq!(run.status.code(), Some(0), "{name}: {log}");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (Table::read(&out.join("results.csv")), summary, log)
}

/// fmpy's co-simulation of `model` alone at the fixed step `h` (its default outputs).
fn run_fmpy(py: &Path, dir: &Path, model: &str, stop: f64, h: f64) -> Table {
    reference::fmpy_alone(py, dir, model, &fmu(model), stop, h)
}

fn unit(name: &str, model: &str) -> String {
    reference::unit(name, &fmu(model))
}

/// Column `ours` of `a` equals fmpy's `theirs` of `b`: bit for bit as doubles,
/// and an integer column (fmpy writes integers exactly, Int64 and UInt64
/// beyond 2^53 too) digit for digit.
fn same_values(model: &str, a: &Table, ours: &str, b: &Table, theirs: &str) {
    same_bits(model, a, ours, b, theirs);
    let (x, y) = (a.text_col(ours), b.text_col(theirs));
    if y.iter().all(|t| !t.is_empty() && t.trim_start_matches('-').bytes().all(|c| c.is_ascii_digit())) {
        assert_eq!(x, y, "{model}: {ours} against fmpy's {theirs}");
    }
}

#[test]
fn every_fmi3_reference_fmu_alone_equals_fmpy_bit_for_bit() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    for (model, stop, h) in MODELS {
        let theirs = run_fmpy(&py, dir.path(), model, stop, h);
        let (ours, _, _) = run_cosim(dir.path(), model, &(header(stop, h) + &unit("u", model)));
        same_bits(model, &ours, "time", &theirs, "time");
        let mut compared = 0;
        for c in theirs.columns.iter().skip(1) {
            same_values(model, &ours, &format!("u.{c}"), &theirs, c);
            compared += 1;
        }
        assert!(compared > 0, "{model}: nothing compared");
        // fmpy records every output but Strings and Binaries; we record those too.
        let (strings, binaries) = if model == "Feedthrough" { (1, 1) } else { (0, 0) };
        assert_eq!(ours.columns.len() - 1, compared + strings + binaries, "{model}: {:?} against fmpy's {:?}", ours.columns, theirs.columns);
    }
}

/// The FMI 3.0 Feedthrough's 64-bit integers, `UInt32` and `Binary` set to
/// values a double cannot hold (2^62 + 1, 2^64 - 1) and passed through a second
/// Feedthrough: every output equals fmpy's of the same start values digit for
/// digit, and the second Feedthrough's equal them (its model.c copies each input
/// to its output); the Binary's bytes come back as the hex text they were set as.
/// Set in the scenario or with `--set`, the same results.
#[test]
fn fmi3_64_bit_integers_and_binaries_are_exact_end_to_end() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    let starts = [("Int64", "4611686018427387905"), ("UInt64", "18446744073709551615"), ("UInt32", "4294967295")];
    let f = fmu("Feedthrough");
    let theirs = dir.path().join("ft64_fmpy.csv");
    let mut args = vec!["simulate".to_string(), f.display().to_string(), "--stop".into(), "1.0".into(), "--step".into(), "0.5".into(), "--out".into(), theirs.display().to_string()];
    for (t, v) in starts {
        args.extend(["--start".to_string(), format!("{t}_input={v}")]);
    }
    fmpy_tool(&py, &args.iter().map(String::as_str).collect::<Vec<_>>());
    let theirs = Table::read(&theirs);
    let mut links = String::new();
    for t in ["Int64", "UInt64", "UInt32", "Binary"] {
        links += &format!("\n[[connection]]\nfrom = \"src.{t}_output\"\nto = \"ft.{t}_input\"\n");
    }
    // 2^64 - 1 is no TOML integer: a UInt64 above i64::MAX is written as decimal text.
    let params = "[unit.parameters]\nInt64_input = 4611686018427387905\nUInt64_input = \"18446744073709551615\"\nUInt32_input = 4294967295\nBinary_input = \"00ff10AB\"\n";
    let in_scenario = header(1.0, 0.5) + &unit("src", "Feedthrough") + params + &unit("ft", "Feedthrough") + &links;
    let by_set = header(1.0, 0.5) + &unit("src", "Feedthrough") + &unit("ft", "Feedthrough") + &links;
    let sets = ["--set", "src.Int64_input=4611686018427387905", "--set", "src.UInt64_input=18446744073709551615", "--set", "src.UInt32_input=4294967295", "--set", "src.Binary_input=00ff10ab"];
    for (name, scenario, args) in [("ft64", in_scenario, &[][..]), ("ft64_set", by_set, &sets[..])] {
        let (ours, _, _) = run_cosim_with(dir.path(), name, &scenario, args);
        for (t, v) in starts {
            let c = format!("{t}_output");
            same_values(name, &ours, &format!("src.{c}"), &theirs, &c);
            assert!(ours.text_col(&format!("ft.{c}")).iter().all(|x| x == v), "{name}: ft.{c} = {:?}", ours.text_col(&format!("ft.{c}")));
        }
        for u in ["src", "ft"] {
            assert!(ours.text_col(&format!("{u}.Binary_output")).iter().all(|x| x == "00ff10ab"), "{name}: {:?}", ours.text_col(&format!("{u}.Binary_output")));
        }
    }
}

/// Stair sets `terminateSimulation` in the step from 8.8 s: the run ends at 9 s
/// as an FMI 2.0 unit's stop request ends it.
#[test]
fn fmi3_terminate_simulation_stops_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let (ours, sum, log) = run_cosim(dir.path(), "stair", &(header(10.0, 0.2) + &unit("u", "Stair")));
    assert!(log.contains("stopped by `u`: fmi3DoStep from t = 8.8 s returned terminateSimulation = true"), "{log}");
    assert_eq!(sum["stop_time"], 9.0);
    assert_eq!(sum["status"], "terminated", "{sum}");
    assert_eq!(*ours.col("time").last().unwrap(), 9.0);
}

/// Each model's outputs through the FMI 3.0 Feedthrough: its outputs equal
/// fmpy's outputs of the model alone, bit for bit; the Feedthrough's own
/// inputs of every supported type set and passed through another Feedthrough.
#[test]
fn fmi3_reference_fmus_through_a_feedthrough_equal_fmpy() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    let links: [(&str, &[(&str, &str, &str)]); 4] = [
        ("BouncingBall", &[("h", "Float64_continuous_input", "Float64_continuous_output"), ("v", "Float64_discrete_input", "Float64_discrete_output")]),
        ("Dahlquist", &[("x", "Float64_continuous_input", "Float64_continuous_output")]),
        ("Stair", &[("counter", "Int32_input", "Int32_output")]),
        ("VanDerPol", &[("x0", "Float64_continuous_input", "Float64_continuous_output"), ("x1", "Float64_discrete_input", "Float64_discrete_output")]),
    ];
    for (model, pairs) in links {
        let (_, stop, h) = MODELS.iter().copied().find(|m| m.0 == model).unwrap();
        let theirs = run_fmpy(&py, dir.path(), model, stop, h);
        let mut s = header(stop, h) + &unit("src", model) + &unit("ft", "Feedthrough");
        for (out, input, _) in pairs {
            s += &format!("\n[[connection]]\nfrom = \"src.{out}\"\nto = \"ft.{input}\"\n");
        }
        let (ours, _, _) = run_cosim(dir.path(), &format!("{model}_ft"), &s);
        for (out, _, ft_out) in pairs {
            same_bits(model, &ours, &format!("src.{out}"), &theirs, out);
            same_bits(model, &ours, &format!("ft.{ft_out}"), &theirs, out);
        }
    }
    // Feedthrough -> Feedthrough, every type: (variable, its setting, the text
    // results.csv shows for it: the value set, as the Feedthrough copies it).
    let types = [
        ("Float32_continuous", "1.25", "1.25"),
        ("Float64_continuous", "-3.5", "-3.5"),
        ("Int8", "-7", "-7"),
        ("UInt8", "200", "200"),
        ("Int16", "-300", "-300"),
        ("UInt16", "60000", "60000"),
        ("Int32", "42", "42"),
        ("UInt32", "4000000000", "4000000000"),
        ("Int64", "-4611686018427387905", "-4611686018427387905"),
        ("UInt64", "\"18446744073709551615\"", "18446744073709551615"),
        ("Boolean", "true", "1"),
        ("Enumeration", "\"Option 2\"", "2"),
        ("String", "'a \"quoted\", text'", "a \"quoted\", text"),
        ("Binary", "\"deadbeef\"", "deadbeef"),
    ];
    let mut s = header(1.0, 0.5) + &unit("src", "Feedthrough") + "[unit.parameters]\n";
    for (t, v, _) in types {
        s += &format!("{t}_input = {v}\n");
    }
    s += &unit("ft", "Feedthrough");
    for (t, _, _) in types {
        s += &format!("\n[[connection]]\nfrom = \"src.{t}_output\"\nto = \"ft.{t}_input\"\n");
    }
    let (ours, _, _) = run_cosim(dir.path(), "ft_ft", &s);
    for (t, _, x) in types {
        let c = format!("ft.{t}_output");
        assert!(ours.text_col(&c).iter().all(|y| y == x), "{c}: {:?}", ours.text_col(&c));
    }
    // Isolated (each Feedthrough in its own host process, beside `cosim`, built
    // afresh): the same file, byte for byte.
    e2e_tests::release_bin("cosim", "cosim-host");
    run_cosim_with(dir.path(), "ft_ft_isolated", &s, &["--isolate-all"]);
    let file = |n: &str| std::fs::read(dir.path().join(n).join("results.csv")).unwrap();
    assert!(file("ft_ft_isolated_out") == file("ft_ft_out"), "isolated results differ from in-process");
}

/// Connections between FMI 3.0 types: the widenings a user expects run and
/// carry the value exactly (Int32 -> Int64, UInt32 -> UInt64 and -> Int64,
/// Int8 -> Int16, UInt8 -> Int32, Float32 -> Float64); a connection that could
/// lose values (a narrowing, signed into unsigned, an integer into a float) is
/// exit 2 from `cosim check`, naming both variables and both types.
#[test]
fn fmi3_connections_widen_without_loss_and_refuse_the_rest_naming_both_types() {
    let dir = tempfile::tempdir().unwrap();
    let widen = [
        ("Int32", "-42", "Int64", "-42"),
        ("UInt32", "4000000000", "UInt64", "4000000000"),
        ("UInt32", "4000000000", "Int64", "4000000000"),
        ("Int8", "-7", "Int16", "-7"),
        ("UInt8", "200", "Int32", "200"),
        ("Float32_continuous", "1.25", "Float64_continuous", "1.25"),
    ];
    for (k, (from, v, to, shown)) in widen.iter().enumerate() {
        let s = header(1.0, 0.5)
            + &unit("src", "Feedthrough")
            + &format!("[unit.parameters]\n{from}_input = {v}\n")
            + &unit("ft", "Feedthrough")
            + &format!("\n[[connection]]\nfrom = \"src.{from}_output\"\nto = \"ft.{to}_input\"\n");
        let (ours, _, _) = run_cosim(dir.path(), &format!("widen{k}"), &s);
        let c = format!("ft.{to}_output");
        assert!(ours.text_col(&c).iter().all(|y| y == shown), "{from} -> {to}: {c} = {:?}", ours.text_col(&c));
    }
    let refused = [
        ("Int64", "Int32"),
        ("UInt64", "Int64"),
        ("Int8", "UInt64"),
        ("Float64_continuous", "Float32_continuous"),
        ("Int32", "Float64_continuous"),
        ("Binary", "String"),
    ];
    for (k, (from, to)) in refused.iter().enumerate() {
        let s = header(1.0, 0.5) + &unit("src", "Feedthrough") + &unit("ft", "Feedthrough") + &format!("\n[[connection]]\nfrom = \"src.{from}_output\"\nto = \"ft.{to}_input\"\n");
        let path = dir.path().join(format!("refused{k}.toml"));
        std::fs::write(&path, s).unwrap();
        let run = Command::new(cosim_bin()).arg("check").arg(&path).env("COSIM_CACHE_DIR", dir.path().join("cache")).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{from} -> {to}: {err}");
        let type_of = |v: &str| v.split('_').next().unwrap().to_string();
        let needle = format!("`src.{from}_output` is {} but `ft.{to}_input` is {}", type_of(from), type_of(to));
        assert!(err.contains(&needle), "{from} -> {to}: expected {needle:?} in {err}");
    }
}

/// A value outside an FMI 3.0 integer type's range, or not of the type, is
/// refused before the run, naming the variable and why.
#[test]
fn fmi3_values_out_of_range_or_type_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ft.toml");
    std::fs::write(&path, header(1.0, 0.5) + &unit("ft", "Feedthrough")).unwrap();
    let cases = [
        ("ft.Int8_input=300", "ft.Int8_input"),
        ("ft.UInt32_input=-1", "`ft.UInt32_input` is UInt32 but the value `-1` is not: it is outside the range of UInt32, [0, 4294967295]"),
        ("ft.UInt32_input=4294967296", "outside the range of UInt32"),
        ("ft.UInt64_input=-1", "`ft.UInt64_input` is UInt64 but the value `-1` is not: it is outside the range of UInt64"),
        ("ft.UInt64_input=18446744073709551616", "outside the range of UInt64, [0, 18446744073709551615]"),
        ("ft.Int64_input=9223372036854775808", "outside the range of Int64, [-9223372036854775808, 9223372036854775807]"),
        ("ft.Int64_input=1.5", "`ft.Int64_input` is Int64 but the value `1.5` is not: Int64 values are integers"),
        ("ft.Binary_input=12", "`ft.Binary_input` is Binary but the value `12` is not: Binary values are hex text in quotes"),
        ("ft.Binary_input=0g", "Binary values are hex text"),
    ];
    for (set, needle) in cases {
        let run = Command::new(cosim_bin()).arg("check").arg(&path).args(["--set", set]).env("COSIM_CACHE_DIR", dir.path().join("cache")).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(needle), "{set}: {err}");
    }
}

/// StateSpace's arrays (sized by its structural parameters m = n = r = 3):
/// elements set one by one equal fmpy given the same start values; a whole
/// array connected to another of the same shape feeds every element to the
/// element of the same index; one element connects to a scalar or another element.
#[test]
fn fmi3_arrays_connect_whole_and_by_element_and_equal_fmpy() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    let (stop, h) = (1.0, 0.1);
    let f = fmu("StateSpace");
    let theirs = dir.path().join("ss_fmpy.csv");
    fmpy_tool(&py, &["simulate", f.to_str().unwrap(), "--stop", "1.0", "--step", "0.1", "--out", theirs.to_str().unwrap(), "--start", "A[1,2]=0.5", "--start", "u[2]=-1"]);
    let theirs = Table::read(&theirs);
    let mut s = header(stop, h) + &unit("a", "StateSpace") + "[unit.parameters]\n\"A[1,2]\" = 0.5\n\"u[2]\" = -1.0\n";
    s += &unit("b", "StateSpace");
    s += &unit("c", "StateSpace");
    s += "\n[[connection]]\nfrom = \"a.y\"\nto = \"b.u\"\n";
    s += "\n[[connection]]\nfrom = \"a.y[3]\"\nto = \"c.u[1]\"\n";
    // Wildcards match outputs; inputs are recorded by their exact names.
    s += "\n[output]\nrecord = [\"a.y*\", \"b.y*\", \"b.u[1]\", \"b.u[2]\", \"b.u[3]\", \"c.u[1]\", \"c.u[2]\", \"c.u[3]\"]\n";
    let (ours, _, _) = run_cosim(dir.path(), "ss_arrays", &s);
    for k in 1..=3 {
        same_bits("StateSpace", &ours, &format!("a.y[{k}]"), &theirs, &format!("y[{k}]"));
        // Jacobi, order 0: b's input at each communication point is a's output there.
        same_bits("StateSpace", &ours, &format!("b.u[{k}]"), &theirs, &format!("y[{k}]"));
    }
    same_bits("StateSpace", &ours, "c.u[1]", &theirs, "y[3]");
    // c's other elements keep their start values (u = 1 2 3).
    assert!(ours.col("c.u[2]").iter().all(|&x| x == 2.0) && ours.col("c.u[3]").iter().all(|&x| x == 3.0));
    // b is driven: its outputs differ from a's from the first step on.
    assert_ne!(ours.col("b.y[1]")[2], ours.col("a.y[1]")[2]);
}

/// Arrays misused in a scenario are exit 2 before the run, each naming the
/// cause: shapes that differ, an array connected to a scalar, a whole array
/// set as a parameter, and a structural parameter (fixed at its start value).
#[test]
fn fmi3_array_misuse_is_refused_naming_the_shapes() {
    let dir = tempfile::tempdir().unwrap();
    let base = header(1.0, 0.5) + &unit("a", "StateSpace") + &unit("b", "StateSpace") + &unit("ft", "Feedthrough");
    let cases: [(&str, &str); 4] = [
        ("\n[[connection]]\nfrom = \"a.y\"\nto = \"b.A\"\n", "`a.y` is an array of shape [3] but `b.A` has shape [3, 3]"),
        ("\n[[connection]]\nfrom = \"a.y\"\nto = \"ft.Float64_continuous_input\"\n", "`a.y` is an array of shape [3] and `ft.Float64_continuous_input` is not"),
        ("\n[[unit]]\nname = \"d\"\nfmu = \"SS\"\n[unit.parameters]\nA = 1.0\n", "`A` is an array of shape [3, 3]: name an element"),
        ("\n[[unit]]\nname = \"d\"\nfmu = \"SS\"\n[unit.parameters]\nm = 2\n", "structural parameter, fixed at its start value 3"),
    ];
    for (i, (extra, needle)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&path, base.clone() + &extra.replace("SS", &fmu("StateSpace").display().to_string())).unwrap();
        let run = Command::new(cosim_bin()).arg("check").arg(&path).env("COSIM_CACHE_DIR", dir.path().join("cache")).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "case {i}: {err}");
        assert!(err.contains(needle), "case {i}: expected {needle:?} in {err}");
    }
}

/// The Reference FMUs that declare `hasEventMode`, with (stop time, fixed step):
/// BouncingBall's bounces are state events, Stair's steps time events (its
/// counter reaching 10 at 9 s sets `terminateSimulation` in the event
/// iteration), Feedthrough and StateSpace have none.
const EVENT_MODELS: [(&str, f64, f64); 4] = [("BouncingBall", 3.0, 0.01), ("Stair", 10.0, 0.2), ("Feedthrough", 2.0, 0.1), ("StateSpace", 2.0, 0.1)];

/// fmpy's `simulate_fmu(..., use_event_mode=True, early_return_allowed=early)`
/// of `model` alone at the output interval `h`.
fn run_fmpy_events(py: &Path, dir: &Path, model: &str, stop: f64, h: f64, early: bool) -> Table {
    let out = dir.join(format!("{model}_events_{early}_fmpy.csv"));
    let f = fmu(model);
    let (stop, h) = (format!("{stop:?}"), format!("{h:?}"));
    let mut args = vec!["simulate", f.to_str().unwrap(), "--stop", &stop, "--step", &h, "--out", out.to_str().unwrap(), "--event-mode"];
    if early {
        args.push("--early-return");
    }
    fmpy_tool(py, &args);
    Table::read(&out)
}

/// The row indices of `t` that are the last at their time: fmpy records a row
/// after each step and another after each event iteration at the same time
/// (before and after the event); a communication point of ours is one row,
/// after the event iteration.
fn last_at_each_time(t: &Table) -> Vec<usize> {
    let times = t.col("time");
    (0..times.len()).filter(|&k| k + 1 == times.len() || times[k + 1].to_bits() != times[k].to_bits()).collect()
}

/// The `[[unit]]` table of `model` with `event_mode = true` (and `early_return = true`).
fn event_unit(name: &str, model: &str, early: bool) -> String {
    unit(name, model) + "event_mode = true\n" + if early { "early_return = true\n" } else { "" }
}

/// Every row of ours equals fmpy's last row at its time (the row after the
/// event iteration), bit for bit in every column fmpy records, and the times
/// are the same up to `until` (fmpy's Stair goes on one step after a stop
/// requested in the event iteration; we stop there, as for a stop request
/// from `fmi3DoStep`). Returns the number of rows compared.
fn same_rows_as_fmpy(label: &str, ours: &Table, theirs: &Table, until: f64) -> usize {
    let last = last_at_each_time(theirs);
    let their_time = theirs.col("time");
    let kept: Vec<usize> = last.into_iter().filter(|&k| their_time[k] <= until).collect();
    let our_time = ours.col("time");
    assert_eq!(our_time.len(), kept.len(), "{label}: {} rows, fmpy's distinct times {} (ours {our_time:?})", our_time.len(), kept.len());
    for c in theirs.columns.iter() {
        let (x, y) = if c == "time" { (our_time.clone(), their_time.clone()) } else { (ours.col(&format!("u.{c}")), theirs.col(c)) };
        for (r, &k) in kept.iter().enumerate() {
            assert!(x[r].to_bits() == y[k].to_bits(), "{label}: {c} = {:e} but fmpy's {:e} at t = {} (row {r})", x[r], y[k], our_time[r]);
        }
    }
    kept.len()
}

/// Event mode (`event_mode = true`: `eventModeUsed`, the initial event
/// iteration, and after each step with `eventHandlingNeeded` event mode,
/// `fmi3UpdateDiscreteStates` until no update is needed, step mode), with and
/// without early return, for each Reference FMU that declares `hasEventMode`:
/// every communication point equals fmpy's
/// `simulate_fmu(use_event_mode=True, early_return_allowed=...)` at the same
/// output interval, bit for bit; isolated the same `results.csv`, byte for byte.
#[test]
fn fmi3_event_mode_and_early_return_equal_fmpy_bit_for_bit() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    e2e_tests::release_bin("cosim", "cosim-host");
    let file = |n: &str| std::fs::read(dir.path().join(format!("{n}_out")).join("results.csv")).unwrap();
    for (model, stop, h) in EVENT_MODELS {
        for early in [false, true] {
            let label = format!("{model}_events_{early}");
            let theirs = run_fmpy_events(&py, dir.path(), model, stop, h, early);
            let scenario = header(stop, h) + &event_unit("u", model, early);
            let (ours, sum, log) = run_cosim(dir.path(), &label, &scenario);
            let until = if model == "Stair" { 9.0 } else { stop };
            let rows = same_rows_as_fmpy(&label, &ours, &theirs, until);
            // fmpy's events: its rows that repeat a time (the row after an event iteration).
            let events = theirs.rows.len() - last_at_each_time(&theirs).len();
            let calls = &sum["instances"]["u"]["calls"];
            let entered = calls["fmi3EnterEventMode"].as_u64().unwrap_or(0) as usize;
            assert_eq!(entered, events, "{label}: {calls}");
            if model == "Stair" {
                // Its last event (9 s) is the one whose iteration asks to stop.
                assert_eq!(sum["status"], "terminated", "{label}: {sum}");
                assert!(log.contains("fmi3UpdateDiscreteStates at t = 9 s returned terminateSimulation = true"), "{label}: {log}");
            }
            // The initial event iteration: one fmi3UpdateDiscreteStates more than event modes entered.
            assert_eq!(calls["fmi3UpdateDiscreteStates"].as_u64().unwrap_or(0) as usize, entered + 1, "{label}: {calls}");
            assert!(rows > 10, "{label}: {rows} rows");
            if model == "BouncingBall" {
                // With early return every event is a communication point (24 in 3 s,
                // the bounces and the steps after them, where the FMU's event
                // indicator crosses back); without, only those at a step's end (1).
                assert!(if early { events > 20 } else { events < 5 }, "{label}: {events} events");
            }
            // Isolated: the early-return time crosses the pipe in the DoStep reply.
            run_cosim_with(dir.path(), &format!("{label}_isolated"), &scenario, &["--isolate-all"]);
            assert!(file(&format!("{label}_isolated")) == file(&label), "{label}: isolated results differ from in-process");
        }
    }
}

/// The times where `v` turns from falling to rising: the rows of a bounce.
fn bounce_times(t: &Table, v: &str) -> Vec<f64> {
    let (time, v) = (t.col("time"), t.col(v));
    (1..v.len()).filter(|&k| v[k - 1] < 0.0 && v[k] > 0.0).map(|k| time[k]).collect()
}

/// BouncingBall with event mode and early return: each bounce is a
/// communication point at the FMU's own event time, so the bounce times are
/// those of the model (against the closed form of the ideal ball, h0 = 1 m,
/// e = 0.7, g = 9.81 m/s^2: t1 = sqrt(2 h0 / g), t_{k+1} = t_k + 2 e^k
/// sqrt(2 h0 / g)); without early return each is the end of the output
/// interval holding it, the same events rounded up to the 0.01 s grid.
#[test]
fn fmi3_early_return_puts_the_bounces_at_their_time() {
    let dir = tempfile::tempdir().unwrap();
    let (stop, h) = (3.0, 0.01);
    let run = |early: bool| run_cosim(dir.path(), &format!("bounce_{early}"), &(header(stop, h) + &event_unit("u", "BouncingBall", early))).0;
    let (early, late) = (bounce_times(&run(true), "u.v"), bounce_times(&run(false), "u.v"));
    // 11 bounces before the ball rests (its velocity after the 11th, 4.43 * 0.7^11 = 0.088 m/s, is below v_min = 0.1 m/s).
    assert_eq!((early.len(), late.len()), (11, 11), "{early:?} {late:?}");
    let (g, e, h0) = (9.81f64, 0.7f64, 1.0f64);
    let fall = (2.0 * h0 / g).sqrt();
    let mut closed = vec![fall];
    for k in 1..11 {
        closed.push(closed[k - 1] + 2.0 * e.powi(k as i32) * fall);
    }
    // The first bounce by hand: the FMU integrates by forward Euler with dt = 1e-3 s
    // (config.h FIXED_SOLVER_STEP), whose fall from rest h_n = h0 - g dt^2 n (n-1) / 2
    // reaches 0 at t (t - dt) = 2 h0 / g, t = t1 + dt/2 to first order, and the event
    // is found at the end of that solver step: t1 < bounce <= t1 + 1.5 dt
    // (measured 0.453 s, t1 + 1.48e-3 s).
    assert!(early[0] > closed[0] && early[0] <= closed[0] + 1.5e-3, "first bounce {} against {}", early[0], closed[0]);
    // Later bounces drift from the ideal ball by the same Euler error, compounded
    // over the shrinking flights (measured 5.3e-3 s at the 2nd, 1.7e-2 s at the 4th,
    // 7.8e-2 s at the 11th): the model's, not the master's.
    let drift: Vec<f64> = early.iter().zip(&closed).map(|(a, b)| a - b).collect();
    assert!(drift.iter().all(|&d| d > 0.0 && d < 0.1), "{drift:?}");
    for k in 0..11 {
        // Early return: at the FMU's event time, on its solver grid (multiples of dt).
        let n = early[k] / 1e-3;
        assert!((n - n.round()).abs() < 1e-6, "bounce {k} at {} is off the FMU's 1e-3 s grid", early[k]);
        // Without: the output point after it (h = 0.01 s), between 0 and one interval later.
        let lag = late[k] - early[k];
        assert!(lag >= 0.0 && lag < h, "bounce {k}: {} with early return, {} without", early[k], late[k]);
        assert!(((late[k] / h).round() * h - late[k]).abs() < 1e-9, "bounce {k}: {} is no output point", late[k]);
    }
}

/// An early return in a system: BouncingBall (early return) drives a
/// Feedthrough. Each early return rolls both units back and retries the step
/// to the bounce, so the ball's columns equal fmpy's ball alone with early
/// return (the Feedthrough does not act back) and the Feedthrough's output is
/// the ball's height at every point, bounces included; with fixed steps too
/// (the states are saved for it), the steps after a bounce go on to the grid.
#[test]
fn fmi3_early_return_in_a_system_rolls_every_unit_back_to_the_event() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    let (stop, h) = (3.0, 0.01);
    let theirs = run_fmpy_events(&py, dir.path(), "BouncingBall", stop, h, true);
    let s = header(stop, h) + &event_unit("u", "BouncingBall", true) + &unit("ft", "Feedthrough")
        + "\n[[connection]]\nfrom = \"u.h\"\nto = \"ft.Float64_continuous_input\"\n";
    let (ours, sum, _) = run_cosim(dir.path(), "ball_ft", &s);
    let rows = same_rows_as_fmpy("ball_ft", &ours, &theirs, stop);
    same_bits("ball_ft", &ours, "ft.Float64_continuous_output", &ours, "u.h");
    // One rollback per early return: per communication point off the output grid k h.
    let off_grid = ours.col("time").iter().filter(|&&t| t.to_bits() != ((t / h).round() * h).to_bits()).count();
    let rejected = sum["rejected_steps"].as_u64().unwrap() as usize;
    assert!(off_grid > 20, "{off_grid} early points in {rows} rows");
    assert_eq!(rejected, off_grid, "rollbacks against early points");
    assert_eq!(sum["instances"]["ft"]["calls"]["fmi3SetFMUState"].as_u64().unwrap() as usize, rejected, "{}", sum["instances"]["ft"]);
}

/// A folder copy of Reference FMU `model` whose description is edited by `edit`.
fn edited_fmu(dir: &Path, model: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let out = dir.join(format!("{model}_edited"));
    let unzip = Command::new("unzip").arg("-q").arg("-o").arg(fmu(model)).arg("-d").arg(&out).status().unwrap();
    assert!(unzip.success(), "unzip {model}");
    let md = out.join("modelDescription.xml");
    let text = std::fs::read_to_string(&md).unwrap();
    let edited = edit(&text);
    assert_ne!(edited, text, "{model}: the edit must apply");
    std::fs::write(&md, edited).unwrap();
    out
}

/// `event_mode` and `early_return` where they cannot be honoured are exit 2
/// before the run, naming the unit and why: an FMU without `hasEventMode`, an
/// FMI 2.0 FMU, an FMU that never returns early, and a system whose other
/// unit cannot roll back (needed when the early unit stops before the others).
#[test]
fn fmi3_event_mode_and_early_return_are_refused_by_name_where_they_cannot_be() {
    let dir = tempfile::tempdir().unwrap();
    let fmi2_ball = std::env::var_os("COSIM_REFERENCE_FMUS").map(PathBuf::from).expect("COSIM_REFERENCE_FMUS names the FMI 2.0 Reference FMUs").join("BouncingBall.fmu");
    assert!(fmi2_ball.is_file(), "{}", fmi2_ball.display());
    let never_early = edited_fmu(dir.path(), "Dahlquist", |t| t.replace("canReturnEarlyAfterIntermediateUpdate=\"true\"", ""));
    let stuck = edited_fmu(dir.path(), "Feedthrough", |t| t.replacen("canGetAndSetFMUState=\"true\"", "canGetAndSetFMUState=\"false\"", 2));
    let unit_at = |name: &str, f: &Path, keys: &str| reference::unit(name, f) + keys;
    let cases = [
        (unit("u", "Dahlquist") + "event_mode = true\n", "event_mode = true: ", "does not declare hasEventMode=\"true\""),
        (unit_at("u", &fmi2_ball, "event_mode = true\n"), "event_mode = true: ", "not an FMI 3.0 co-simulation unit"),
        (unit_at("u", &never_early, "early_return = true\n"), "early_return = true: ", "declares neither mightReturnEarlyFromDoStep nor canReturnEarlyAfterIntermediateUpdate"),
        (
            event_unit("u", "BouncingBall", true) + &unit_at("ft", &stuck, ""),
            "early_return = true on unit `u` cannot be honoured",
            "unit `ft` cannot save its state",
        ),
    ];
    for (k, (units, key, why)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("refused{k}.toml"));
        std::fs::write(&path, header(1.0, 0.1) + units).unwrap();
        let run = Command::new(cosim_bin()).arg("run").arg(&path).arg("--out").arg(dir.path().join(format!("refused{k}_out"))).env("COSIM_CACHE_DIR", dir.path().join("cache")).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "case {k}: {err}");
        assert!(err.contains(key) && err.contains(why), "case {k}: expected {key:?} and {why:?} in {err}");
        assert!(err.contains("u: ") || err.contains("`u`"), "case {k}: the unit is not named in {err}");
    }
}
