//! `--set UNIT.VAR=VALUE` on a parsed scenario (`Scenario::apply_set`): it
//! replaces that variable's setting and leaves every other one alone.

mod common;
use common::*;
use cosim::scenario::Scenario;

#[test]
fn a_set_replaces_only_its_own_variables_setting() {
    let d = tempfile::tempdir().unwrap();
    let text = format!(
        "[simulation]\nstop_time = 1.0\n\n[algorithm]\nstep = 0.25\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\ngain = 1.0\noffset = 2.0\n",
        fmu("test_faulty")
    );
    let mut s = Scenario::parse(&text, &d.path().join("s.toml")).unwrap_or_else(|e| panic!("{e}"));
    s.apply_set("f.gain=5.0").unwrap_or_else(|e| panic!("{e}"));
    let mut settings: Vec<(String, String)> = s.units[0].settings.iter().map(|x| (x.variable.clone(), x.value.to_string())).collect();
    settings.sort();
    assert_eq!(settings, [("gain".to_string(), "5.0".to_string()), ("offset".to_string(), "2.0".to_string())]);
}
