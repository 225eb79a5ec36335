//! Where each unit of a plan runs (`System::build`, `UnitPlan::isolate` and
//! `UnitPlan::timeout_s`): as the scenario's `isolate` and `timeout_s` say.
//! No unit runs.

mod common;
use common::*;

#[test]
fn each_unit_is_hosted_as_its_scenario_says() {
    // `f` in process (no timeout), `g` isolated without a timeout, `h`
    // isolated with timeout_s = 2.5 s.
    let d = tempfile::tempdir().unwrap();
    let f = fmu("test_faulty");
    let text = format!(
        "[simulation]\nstop_time = 1.0\n\n[algorithm]\nstep = 0.25\n\n[[unit]]\nname = \"f\"\nfmu = \"{f}\"\n\n[[unit]]\nname = \"g\"\nfmu = \"{f}\"\nisolate = true\n\n[[unit]]\nname = \"h\"\nfmu = \"{f}\"\nisolate = true\ntimeout_s = 2.5\n"
    );
    let sys = system(d.path(), &text);
    let hosting: Vec<(&str, bool, Option<f64>)> = sys.units.iter().map(|u| (u.name.as_str(), u.isolate, u.timeout_s)).collect();
    assert_eq!(hosting, [("f", false, None), ("g", true, None), ("h", true, Some(2.5))]);
}
