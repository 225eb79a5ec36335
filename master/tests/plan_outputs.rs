//! The values the plan reads from each unit at every communication point
//! (`System::build`, `UnitPlan::outputs`): each recorded or connected output
//! once, under its own value reference, the one the FMU's
//! `modelDescription.xml` gives it. No unit runs.

mod common;
use common::*;

#[test]
fn each_output_is_read_once_under_its_own_value_reference() {
    // test_faulty has two Real outputs, y and z, and an Integer one,
    // rendezvous_missed; every output is recorded (no `record`), and f.y also
    // feeds g.u: f.y is read once for both.
    let d = tempfile::tempdir().unwrap();
    let f = fmu("test_faulty");
    let text = format!(
        "[simulation]\nstop_time = 1.0\n\n[algorithm]\nstep = 0.25\n\n[[unit]]\nname = \"f\"\nfmu = \"{f}\"\n\n[[unit]]\nname = \"g\"\nfmu = \"{f}\"\n\n[[connection]]\nfrom = \"f.y\"\nto = \"g.u\"\n"
    );
    let sys = system(d.path(), &text);
    let mut seen = Vec::new();
    for (k, &(u, o)) in sys.columns.iter().enumerate() {
        let unit = &sys.units[u];
        let name = &unit.output_names[o];
        assert_eq!(sys.column_names[k], format!("{}.{name}", unit.name), "column {k}");
        let declared = unit.fmu.md.find(name).unwrap_or_else(|| panic!("{name} not in the model description")).var_ref();
        assert_eq!(unit.outputs[o], declared, "{}.{name}: read under value reference {}, declared {declared}", unit.name, unit.outputs[o]);
        seen.push(sys.column_names[k].clone());
    }
    seen.sort();
    assert_eq!(seen, ["f.rendezvous_missed", "f.y", "f.z", "g.rendezvous_missed", "g.y", "g.z"]);
    for unit in &sys.units {
        let mut vrs = unit.outputs.clone();
        vrs.sort();
        vrs.dedup();
        assert_eq!(vrs.len(), unit.outputs.len(), "{}: an output read twice: {:?}", unit.name, unit.output_names);
    }
}
