//! Every FMI 2.0 type through the master (`test_types`: an input and outputs
//! of Real, Integer, Boolean and String): typed connections, start values and
//! `--set`, record patterns, `results.csv` (Booleans 0/1, Integers as
//! integers, Strings quoted per RFC 4180), mistyped connections refused by
//! `cosim check` (exit 2, both variables named), and discrete signals held
//! and kept out of the error estimate. Enumerations: `tests/tests/reference_fmus.rs`
//! (the Reference FMUs' Feedthrough; our exporter declares none).

mod common;
use common::*;
use std::path::Path;

/// Two `test_types` units `a -> b`, `a`'s inputs set in the scenario; `extra` is appended.
fn two_units(algorithm: &str, connections: &[(&str, &str)], extra: &str) -> String {
    let mut s = format!(
        "[simulation]\nstop_time = 1.0\n\n[algorithm]\n{algorithm}\n\n[[unit]]\nname = \"a\"\nfmu = \"{f}\"\n[unit.parameters]\nx = 1.5\nn = 4\nb = true\ns = 'say \"hi\", ok'\n\n[[unit]]\nname = \"b\"\nfmu = \"{f}\"\n",
        f = fmu("test_types")
    );
    for (from, to) in connections {
        s.push_str(&format!("\n[[connection]]\nfrom = \"{from}\"\nto = \"{to}\"\n"));
    }
    s.push_str(extra);
    s
}

const ALL: [(&str, &str); 4] = [("a.y", "b.x"), ("a.n_out", "b.n"), ("a.not_b", "b.b"), ("a.text", "b.s")];

fn write(dir: &Path, text: &str) -> String {
    let p = dir.join("types.toml");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// The header and the rows of `results.csv`, as text.
fn csv(dir: &Path) -> (String, Vec<String>) {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = text.lines().map(str::to_string);
    (lines.next().unwrap(), lines.collect())
}

#[test]
fn connections_of_every_type_carry_their_values_into_results_csv() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), &two_units("step = 0.25", &ALL, "\n[output]\nrecord = [\"a.*\", \"b.*\"]\n"));
    let out = d.path().join("out");
    let (code, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (header, rows) = csv(&out);
    assert_eq!(
        header,
        "time,a.y,a.n_out,a.not_b,a.text,a.steps,a.stair,b.y,b.n_out,b.not_b,b.text,b.steps,b.stair"
    );
    // a: x = 1.5, n = 4 -> 5, b = true -> 0, s -> s + "!"; b gets a's outputs:
    // 1.5, 5 -> 6, false -> 1, and one more "!". The String in RFC 4180 quotes.
    assert_eq!(rows[0], r#"0,1.5,5,0,"say ""hi"", ok!",0,0,1.5,6,1,"say ""hi"", ok!!",0,0"#);
    assert_eq!(rows[4], r#"1,1.5,5,0,"say ""hi"", ok!",4,4,1.5,6,1,"say ""hi"", ok!!",4,4"#);
    assert_eq!(rows.len(), 5);
}

#[test]
fn set_and_start_values_of_every_type() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), &two_units("step = 0.5", &[], "\n[output]\nrecord = [\"a.y\", \"a.n_out\", \"a.not_b\", \"a.text\", \"b.text\", \"b.n_out\"]\n"));
    let out = d.path().join("out");
    let (code, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap(), "--set", "a.n=-7", "--set", "a.b=false", "--set", "a.s=plain", "--set", "a.x=2"]);
    assert_eq!(code, 0, "{err}");
    let (header, rows) = csv(&out);
    assert_eq!(header, "time,a.y,a.n_out,a.not_b,a.text,b.text,b.n_out");
    // b's unconnected inputs keep their start values ("", 0).
    assert_eq!(rows[0], r#"0,2,-6,1,"plain!","!",1"#);
    // A value of the wrong type, an Integer out of range: exit 2 naming the variable.
    for (set, needle) in [
        ("a.n=1.5", "`a.n` is Integer but the value `1.5` is not"),
        ("a.b=3", "`a.b` is Boolean"),
        ("a.n=3000000000", "`a.n` is Integer"),
        ("a.stair_period=20", "--set: `a.stair_period` = 20 is outside its declared range [0.001, 10]"),
        ("a.stair_period=0", "--set: `a.stair_period` = 0 is outside its declared range [0.001, 10]"),
    ] {
        let (code, _, err) = cli(&["check", &s, "--set", set]);
        assert_eq!(code, 2, "{set}: {err}");
        assert!(err.contains(needle), "{set}: {err}");
    }
}

#[test]
fn a_parameter_outside_its_range_in_the_scenario_names_file_line_and_variable() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), &two_units("step = 0.5", &[], "").replace("x = 1.5\n", "x = 1.5\nstair_period = 11.0\n"));
    let (code, _, err) = cli(&["check", &s]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("{s}:12: `a.stair_period` = 11 is outside its declared range [0.001, 10]")), "{err}");
}

#[test]
fn mistyped_connections_are_refused_naming_both_variables() {
    let d = tempfile::tempdir().unwrap();
    for (from, to, needle) in [
        ("a.y", "b.n", "type mismatch: `a.y` is Real but `b.n` is Integer"),
        ("a.not_b", "b.x", "type mismatch: `a.not_b` is Boolean but `b.x` is Real"),
        ("a.text", "b.b", "type mismatch: `a.text` is String but `b.b` is Boolean"),
        ("a.n_out", "b.s", "type mismatch: `a.n_out` is Integer but `b.s` is String"),
    ] {
        let s = write(d.path(), &two_units("step = 0.5", &[(from, to)], ""));
        let (code, _, err) = cli(&["check", &s]);
        assert_eq!(code, 2, "{from} -> {to}: {err}");
        // file and line of the [[connection]] (after the two units' 20 lines)
        assert!(err.contains(&format!("{s}:20: {needle}")), "{err}");
    }
}

#[test]
fn record_patterns_match_every_type() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), &two_units("step = 0.5", &[], "\n[output]\nrecord = [\"a.st*\", \"b.text\", \"a.n\"]\n"));
    let (code, out, err) = cli(&["check", &s]);
    assert_eq!(code, 0, "{err}");
    // a.steps, a.stair (wildcard: outputs), b.text, and the input a.n by its exact name
    assert!(out.contains("4 recorded variables"), "{out}");
    let s = write(d.path(), &two_units("step = 0.5", &[], "\n[output]\nrecord = [\"a.nothing*\"]\n"));
    let (code, _, err) = cli(&["check", &s]);
    assert_eq!(code, 2);
    assert!(err.contains("record pattern `a.nothing*` matches no Real variable, nor one of another type"), "{err}");
}

#[test]
fn discrete_signals_are_held_and_not_in_the_error_estimate() {
    // `a.stair` jumps every 0.25 s; under error control a jump held as a
    // discrete signal costs no rejection and no forced step, whatever rtol.
    let d = tempfile::tempdir().unwrap();
    let alg = "step = 0.01\nmin_step = 1e-8\nmax_step = 0.05\nrtol = 1e-6\nextrapolation = 1";
    let s = write(d.path(), &two_units(alg, &[("a.stair", "b.n"), ("a.y", "b.x")], "\n[output]\nrecord = [\"b.n_out\"]\n"));
    let (code, plan, err) = cli(&["check", &s]);
    assert_eq!(code, 0, "{err}");
    assert!(plan.contains("a.stair -> b.n: no error test; discrete: held over the step, not in the error estimate"), "{plan}");
    assert!(plan.contains("a.y -> b.x: atol"), "{plan}");
    let out = d.path().join("out");
    let (code, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let sum = summary(&out);
    assert_eq!(sum["rejected_steps"], 0, "{sum}");
    assert_eq!(sum["forced_steps"], 0, "{sum}");
    // b sees the stair (n_out = stair + 1) at the communication points.
    let (_, rows) = csv(&out);
    let last = rows.last().unwrap();
    assert_eq!(last, "1,5", "{rows:?}");
}
