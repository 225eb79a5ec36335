//! The plan `System::build` makes of a scenario, and the checks against the
//! units' descriptions it refuses a scenario by, through the library with no
//! unit run: the feedthrough order and its loops (which unit is read once
//! after its inputs, the Gauss-Seidel order), the plan of a coupling, the
//! start-value check of unconnected inputs, the typed settings, model
//! exchange's defaults, and FMI 3.0 arrays connected element by element.
//! The expected plans follow from the scenarios by hand: `test_faulty`'s `z`
//! feeds through from its input `u`, its `y` does not; `test_osc_mass2`'s
//! `f_c` feeds through from `x1`, `v1`, `test_osc_mass1` has states only.

mod common;
use common::*;
use cosim::scenario::Scenario;
use cosim::system::System;
use std::path::Path;

/// The system of scenario `text` (written into `dir`), or the error's text.
fn build(dir: &Path, text: &str) -> Result<System, String> {
    let path = dir.join("scenario.toml");
    std::fs::write(&path, text).unwrap();
    let s = Scenario::load(&path).map_err(|e| e.to_string())?;
    System::build(s).map_err(|e| e.to_string())
}

fn refused(dir: &Path, text: &str, needle: &str) -> String {
    match build(dir, text) {
        Ok(_) => panic!("accepted; expected a refusal with `{needle}`:\n{text}"),
        Err(e) => {
            assert!(e.contains(needle), "refused with `{e}`, not `{needle}`");
            e
        }
    }
}

/// `test_faulty` units named `names` (parameters `parameters` on each) to 1 s,
/// then `more` (connections).
fn faulty_units(names: &[&str], parameters: &str, more: &str) -> String {
    let mut s = String::from("[simulation]\nstop_time = 1.0\n\n[algorithm]\nstep = 0.1\n");
    for n in names {
        s += &format!("\n[[unit]]\nname = \"{n}\"\nfmu = \"{}\"\n[unit.parameters]\n{parameters}\n", fmu("test_faulty"));
    }
    s + more
}

fn connect(from: &str, to: &str) -> String {
    format!("\n[[connection]]\nfrom = \"{from}\"\nto = \"{to}\"\n")
}

#[test]
fn the_feedthrough_order_reads_a_unit_after_its_inputs_when_every_read_output_feeds_through() {
    let d = tempfile::tempdir().unwrap();
    // c <- b <- a through z (feedthrough), declared c, b, a (indices 0, 1, 2):
    // the order follows the edges a -> b -> c, units without inputs (a) left out.
    let chain = faulty_units(&["c", "b", "a"], "", &(connect("a.z", "b.u") + &connect("b.z", "c.u")));
    let o = build(d.path(), &chain).unwrap().ordering;
    assert_eq!(o.propagation, [1, 0], "b then c");
    assert!(!o.has_loops && o.loops.is_empty());
    // b and c have inputs, feedthrough, and only feedthrough outputs read: read
    // once after their inputs; a has no inputs.
    assert_eq!(o.read_after_inputs, [true, true, false]);
    // A state output of b read as well (b.y -> d.u): b must be read before its inputs are set.
    let state = faulty_units(&["c", "b", "a", "d"], "", &(connect("a.z", "b.u") + &connect("b.z", "c.u") + &connect("b.y", "d.u")));
    let o = build(d.path(), &state).unwrap().ordering;
    assert_eq!(o.read_after_inputs, [true, false, false, true]);
    // A unit reading only y (no feedthrough) from a: a -> e is no feedthrough edge.
    let o = build(d.path(), &faulty_units(&["e", "a"], "", &connect("a.y", "e.u"))).unwrap().ordering;
    assert_eq!((o.propagation.as_slice(), o.read_after_inputs.as_slice()), (&[0][..], &[true, false][..]));
}

#[test]
fn an_algebraic_loop_is_found_and_reads_no_unit_after_its_inputs() {
    let d = tempfile::tempdir().unwrap();
    // x <-> y through z, w reads y: the loop is [x, y] (w is not in it).
    let text = faulty_units(&["w", "x", "y"], "", &(connect("x.z", "y.u") + &connect("y.z", "x.u") + &connect("y.z", "w.u")));
    let o = build(d.path(), &text).unwrap().ordering;
    assert!(o.has_loops);
    assert_eq!(o.loops, [vec![1, 2]]);
    assert_eq!(o.read_after_inputs, [false, false, false], "with loops every unit is read before");
}

#[test]
fn gauss_seidel_starts_a_cycle_at_the_unit_without_feedthrough() {
    // The oscillator with m2 declared first: the cycle m1 <-> m2 is entered at
    // m1 (no feedthrough, index 1), not at the lowest index m2.
    let d = tempfile::tempdir().unwrap();
    let text = oscillator(1.0, "kind = \"gauss-seidel\"\nstep = 0.01", "", "", "");
    let m2_first = {
        let (head, rest) = text.split_once("[[unit]]\nname = \"m1\"").unwrap();
        let (m1, tail) = rest.split_once("[[unit]]\nname = \"m2\"").unwrap();
        let (m2, tail) = tail.split_once("[[connection]]").unwrap();
        format!("{head}[[unit]]\nname = \"m2\"{m2}[[unit]]\nname = \"m1\"{m1}[[connection]]{tail}")
    };
    let sys = build(d.path(), &m2_first).unwrap();
    assert_eq!(sys.units[0].name, "m2");
    assert_eq!(sys.ordering.gauss_seidel, [1, 0]);
    assert_eq!(sys.ordering.propagation, [0, 1], "m2 (feeds through) first, then m1");
    assert_eq!(sys.ordering.read_after_inputs, [true, false]);
}

#[test]
fn a_coupling_is_planned_on_the_connections_and_the_linearisation_inputs() {
    // Force m2 (index 1), motion m1 (index 0): m1's input f_c (its input 0) is
    // the coupled force, unknown m2.f_c; the knowns are m2's inputs x1, v1 fed by
    // m1's outputs 0 and 1; partials f_c__d_x1 (known 0), f_c__d_v1 (known 1).
    let d = tempfile::tempdir().unwrap();
    let text = oscillator(1.0, "step = 0.01", "", "", "") + "\n[[coupling]]\nforce = \"m2\"\nmotion = \"m1\"\n";
    let sys = build(d.path(), &text).unwrap();
    let [c] = sys.couplings.as_slice() else { panic!("{} couplings", sys.couplings.len()) };
    let (m1, m2) = (&sys.units[0], &sys.units[1]);
    let vr = |p: &cosim::system::UnitPlan, name: &str| p.fmu.md.find(name).unwrap().var_ref();
    assert_eq!((c.force_unit, c.motion_unit), (1, 0));
    assert_eq!(c.unknowns, [vr(m2, "f_c")]);
    assert_eq!(m1.inputs[c.forces[0].input].name, "f_c");
    assert_eq!((c.forces.len(), c.forces[0].unknown), (1, 0));
    assert_eq!(c.knowns, [vr(m2, "x1"), vr(m2, "v1")]);
    assert_eq!(c.known_src, [0, 1]);
    let partials: Vec<(&str, cosim::fmi::VarRef, usize, usize)> = c.partials.iter().map(|p| (p.name.as_str(), p.vr, p.force, p.known)).collect();
    assert_eq!(partials, [("f_c__d_x1", vr(m1, "f_c__d_x1"), 0, 0), ("f_c__d_v1", vr(m1, "f_c__d_v1"), 0, 1)]);
    assert_eq!(c.line, text.lines().position(|l| l == "[[coupling]]").unwrap() + 1);
}

#[test]
fn bad_couplings_are_refused_naming_what_is_wrong() {
    let d = tempfile::tempdir().unwrap();
    let base = oscillator(1.0, "step = 0.01", "", "", "");
    let coupling = |force: &str, motion: &str| format!("\n[[coupling]]\nforce = \"{force}\"\nmotion = \"{motion}\"\n");
    refused(d.path(), &(base.clone() + &coupling("m2", "m9")), "[[coupling]] motion = \"m9\": the scenario declares no unit `m9`");
    refused(d.path(), &(base.clone() + &coupling("m9", "m1")), "[[coupling]] force = \"m9\": the scenario declares no unit `m9`");
    refused(d.path(), &(base.clone() + &coupling("m2", "m2")), "force and motion are the same unit `m2`");
    refused(d.path(), &(base.clone() + &coupling("m1", "m2")), "does not provide directional derivatives");
    let twice = base.clone() + &coupling("m2", "m1") + &coupling("m2", "m1");
    let e = refused(d.path(), &twice, "[[coupling]] force = \"m2\", motion = \"m1\" is declared twice (also at line");
    let first = twice.lines().position(|l| l == "[[coupling]]").unwrap() + 1;
    assert!(e.contains(&format!("(also at line {first})")), "{e}");
    // One way only: the force connection removed.
    let one_way = base.replace("[[connection]]\nfrom = \"m2.f_c\"\nto = \"m1.f_c\"\n", "") + &coupling("m2", "m1");
    refused(d.path(), &one_way, "found 0 connection(s) `m2` -> `m1` and 2 `m1` -> `m2`");
    // The kinematic connections removed (m2's inputs keep their starts).
    let other_way = base.replace("[[connection]]\nfrom = \"m1.x1\"\nto = \"m2.x1\"\n", "").replace("[[connection]]\nfrom = \"m1.v1\"\nto = \"m2.v1\"\n", "") + &coupling("m2", "m1");
    refused(d.path(), &other_way, "found 1 connection(s) `m2` -> `m1` and 0 `m1` -> `m2`");
    // A linearisation input set by hand.
    let set = oscillator(1.0, "step = 0.01", "f_c__d_v1 = 2.0", "", "") + &coupling("m2", "m1");
    refused(d.path(), &set, "`m1.f_c__d_v1` is set by the coupling at every step; remove it from [unit.parameters]");
    // A linearisation input fed by a connection (test_faulty's unitless y -> m1.f_c__d_x1).
    let fed = format!("{base}\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n{}{}", fmu("test_faulty"), connect("f.y", "m1.f_c__d_x1"), coupling("m2", "m1"));
    refused(d.path(), &fed, "`m1.f_c__d_x1` is set by the coupling and must not be connected");
    // A motion unit with none of the linearisation inputs: a test_faulty fed by m2.f_c, feeding m2.
    let none = format!(
        "[simulation]\nstop_time = 1.0\n[algorithm]\nstep = 0.01\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[[unit]]\nname = \"m2\"\nfmu = \"{}\"\n{}{}{}",
        fmu("test_faulty"),
        fmu("test_osc_mass2"),
        connect("m2.f_c", "f.u"),
        connect("f.y", "m2.x1"),
        coupling("m2", "f")
    );
    refused(d.path(), &none, "has none of the linearisation inputs <F_in>__d_<k> for these connections (looked for e.g. u__d_y)");
}

/// An unpacked copy of test_faulty in `d` whose input `u` has no start value.
fn faulty_without_start(d: &Path) -> String {
    let dir = d.join("nostart");
    let file = std::fs::File::open(fmus().join("test_faulty.fmu")).unwrap();
    zip::ZipArchive::new(file).unwrap().extract(&dir).unwrap();
    let p = dir.join("modelDescription.xml");
    let x = std::fs::read_to_string(&p).unwrap();
    let i = x.find("name=\"u\"").unwrap();
    let j = i + x[i..].find(" start=\"0.0\"").unwrap();
    let mut y = x.clone();
    y.replace_range(j..j + 12, "");
    std::fs::write(&p, y).unwrap();
    dir.display().to_string()
}

#[test]
fn an_input_without_a_start_value_is_connected_or_set() {
    let d = tempfile::tempdir().unwrap();
    let nostart = faulty_without_start(d.path());
    let two = |parameters: &str, more: &str| faulty_units(&["a", "b"], parameters, more).replace(&fmu("test_faulty"), &nostart);
    // Neither: refused, naming the input and the FMU, even with another setting.
    let e = refused(d.path(), &two("gain = 1.0", &connect("a.z", "b.u")), "input `a.u` (");
    assert!(e.contains("is not connected and has no start value") && e.contains(&nostart), "{e}");
    // Both connected, or set: accepted.
    build(d.path(), &two("", &(connect("a.z", "b.u") + &connect("b.y", "a.u")))).unwrap();
    build(d.path(), &two("u = 2.0", "")).unwrap();
}

#[test]
fn settings_are_typed_by_the_variable_they_name() {
    let d = tempfile::tempdir().unwrap();
    let ft = reference_fmu_in("COSIM_REFERENCE_FMUS3", "Feedthrough").display().to_string();
    let unit = |parameters: &str| format!("[simulation]\nstop_time = 1.0\n[algorithm]\nstep = 0.1\n[[unit]]\nname = \"ft\"\nfmu = \"{ft}\"\n[unit.parameters]\n{parameters}\n");
    let settings = |parameters: &str| build(d.path(), &unit(parameters)).unwrap().units[0].settings.clone();
    use cosim::fmi::md::StartValue as V;
    // An Enumeration by item name or value; an Int32 within i32; a Real from a TOML integer.
    let s = settings("Enumeration_input = \"Option 2\"\nInt32_input = -2147483648\nFloat64_tunable_parameter = 3\nInt64_input = 5000000000\nBoolean_input = true");
    let got: Vec<(&str, &V)> = s.iter().map(|(_, n, v)| (n.as_str(), v)).collect();
    // (A TOML table's keys come in name order.)
    assert_eq!(got, [("Boolean_input", &V::Boolean(true)), ("Enumeration_input", &V::Integer(2)), ("Float64_tunable_parameter", &V::Real(3.0)), ("Int32_input", &V::Integer(i32::MIN)), ("Int64_input", &V::Int64(5_000_000_000))]);
    // Each with the value reference of its variable (Feedthrough's modelDescription.xml).
    assert_eq!(s.iter().map(|(vr, _, _)| *vr).collect::<Vec<_>>(), [27, 33, 6, 19, 23].map(cosim::fmi::VarRef::scalar));
    refused(d.path(), &unit("Enumeration_input = \"Option 3\""), "`ft.Enumeration_input` is an Enumeration of type `Option`: `Option 3` is none of its items (Option 1 = 1, Option 2 = 2)");
    refused(d.path(), &unit("Int32_input = 2147483648"), "`ft.Int32_input` is Integer but the value `2147483648` is not");
    refused(d.path(), &unit("Float64_continuous_output = 1.0"), "`ft.Float64_continuous_output` is an output and cannot be set (only parameters and inputs)");
    refused(d.path(), &unit("Boolean_input = 1"), "`ft.Boolean_input` is Boolean but the value `1` is not");
    refused(d.path(), &unit("Int64_input = 1.5"), "`ft.Int64_input` is Int64 but the value `1.5` is not: Int64 values are integers");
    refused(d.path(), &unit("nothing = 1.0"), "unit `ft` (");
}

#[test]
fn a_model_exchange_unit_gets_its_solver_defaults_and_a_co_simulation_unit_none() {
    let d = tempfile::tempdir().unwrap();
    let vdp = reference_fmu_in("COSIM_REFERENCE_FMUS", "VanDerPol").display().to_string();
    let unit = |fmu: &str, keys: &str| format!("[simulation]\nstop_time = 1.0\n[algorithm]\nstep = 0.1\n[[unit]]\nname = \"v\"\nfmu = \"{fmu}\"\n{keys}\n");
    let me = |keys: &str| build(d.path(), &unit(&vdp, keys)).unwrap().units[0].model_exchange.clone();
    // The defaults (book: reference/scenario.md): bdf, rtol 1e-6, atol 1e-3 rtol.
    let m = me("kind = \"model-exchange\"").expect("a model-exchange unit");
    assert_eq!((m.method.name(), m.rtol, m.atol), ("bdf", 1e-6, 1e-3 * 1e-6));
    let m = me("kind = \"model-exchange\"\nrtol = 1e-4").unwrap();
    assert_eq!((m.rtol, m.atol), (1e-4, 1e-3 * 1e-4));
    let m = me("kind = \"model-exchange\"\nsolver = \"rk45\"\natol = 1e-9").unwrap();
    assert_eq!((m.method.name(), m.rtol, m.atol), ("rk45", 1e-6, 1e-9));
    // The FMU has both interfaces: without `kind` it runs as co-simulation.
    assert!(me("").is_none() && me("kind = \"co-simulation\"").is_none());
    refused(d.path(), &unit(&vdp, "rtol = 1e-4"), "solver, rtol and atol are settings of a model-exchange unit");
    refused(d.path(), &unit(&fmu("test_faulty"), "kind = \"model-exchange\""), "unit `v`: kind = \"model-exchange\" but");
}

#[test]
fn whole_fmi3_arrays_connect_element_by_element() {
    // StateSpace: output y and input u of shape [3] (m = r = 3), A of shape [3, 3].
    let d = tempfile::tempdir().unwrap();
    let ss = reference_fmu_in("COSIM_REFERENCE_FMUS3", "StateSpace").display().to_string();
    let two = |more: &str| format!("[simulation]\nstop_time = 1.0\n[algorithm]\nstep = 0.1\n[[unit]]\nname = \"a\"\nfmu = \"{ss}\"\n[[unit]]\nname = \"b\"\nfmu = \"{ss}\"\n{more}");
    let sys = build(d.path(), &two(&connect("a.y", "b.u"))).unwrap();
    let fed: Vec<(&str, usize, String)> = sys.units[1].inputs.iter().map(|i| (i.name.as_str(), i.src_unit, sys.units[0].output_names[i.src_out].clone())).collect();
    assert_eq!(fed, [("u[1]", 0, "y[1]".to_string()), ("u[2]", 0, "y[2]".to_string()), ("u[3]", 0, "y[3]".to_string())]);
    refused(d.path(), &two(&connect("a.y", "b.A")), "`a.y` is an array of shape [3] but `b.A` has shape [3, 3]");
    refused(d.path(), &two(&connect("a.y[1]", "b.u")), "`b.u` is an array of shape [3] and `a.y[1]` is not");
    // One element to one element: a scalar connection.
    let sys = build(d.path(), &two(&connect("a.y[2]", "b.u[3]"))).unwrap();
    assert_eq!(sys.units[1].inputs.iter().map(|i| i.name.as_str()).collect::<Vec<_>>(), ["u[3]"]);
}
