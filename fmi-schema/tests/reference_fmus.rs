//! The FMI 2.0 model descriptions of the Modelica Association's Reference FMUs
//! (tests/data, copied from the Reference-FMUs sources, BSD-2-Clause) read
//! exactly as written in the files: the expected values below are transcribed
//! by hand from the XML files, element by element.

use fmi_schema::fmi2::*;

const BOUNCING_BALL: &str = include_str!("data/BouncingBall.xml");
const DAHLQUIST: &str = include_str!("data/Dahlquist.xml");
const FEEDTHROUGH: &str = include_str!("data/Feedthrough.xml");
const STAIR: &str = include_str!("data/Stair.xml");
const VAN_DER_POL: &str = include_str!("data/VanDerPol.xml");
const ALL: [(&str, &str); 5] = [
    ("BouncingBall", BOUNCING_BALL),
    ("Dahlquist", DAHLQUIST),
    ("Feedthrough", FEEDTHROUGH),
    ("Stair", STAIR),
    ("VanDerPol", VAN_DER_POL),
];

/// (name, valueReference, causality, variability, initial as written, base type, start as text)
type Row = (&'static str, u32, Causality, Variability, Option<Initial>, VarType, Option<&'static str>);

fn start_text(v: &ScalarVariable) -> Option<String> {
    match &v.kind {
        VariableKind::Real(r) => r.start.map(|x| x.to_string()),
        VariableKind::Integer(i) => i.start.map(|x| x.to_string()),
        VariableKind::Boolean(b) => b.start.map(|x| x.to_string()),
        VariableKind::String(s) => s.start.clone(),
        VariableKind::Enumeration(e) => e.start.map(|x| x.to_string()),
    }
}

fn check_rows(md: &ModelDescription, rows: &[Row]) {
    assert_eq!(md.model_variables.len(), rows.len(), "{}: number of variables", md.model_name);
    for (v, &(name, vr, c, var, init, ty, start)) in md.model_variables.iter().zip(rows) {
        assert_eq!(v.name, name);
        assert_eq!(v.value_reference, vr, "{name}");
        assert_eq!(v.causality, c, "{name}");
        assert_eq!(v.variability, var, "{name}");
        assert_eq!(v.initial, init, "{name}");
        assert_eq!(v.var_type(), ty, "{name}");
        assert_eq!(start_text(v).as_deref(), start, "{name}");
    }
}

fn unknown(index: u32, deps: Option<&[u32]>, kinds: Option<&[DependencyKind]>) -> Unknown {
    Unknown { index, dependencies: deps.map(<[u32]>::to_vec), dependencies_kind: kinds.map(<[DependencyKind]>::to_vec) }
}

fn real(v: &ScalarVariable) -> &RealVariable {
    match &v.kind {
        VariableKind::Real(r) => r,
        other => panic!("{} is {other:?}", v.name),
    }
}

use Causality::*;
use DependencyKind as K;
use VarType as T;
use Variability::*;

#[test]
fn bouncing_ball() {
    let md = read(BOUNCING_BALL).unwrap();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "BouncingBall");
    assert_eq!(md.guid, "{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}");
    assert_eq!(md.about.description.as_deref(), Some("This model calculates the trajectory, over time, of a ball dropped from a height of 1 m"));
    assert_eq!(md.about.generation_tool.as_deref(), Some("Reference FMUs (development build)"));
    assert_eq!(md.number_of_event_indicators, Some(1));
    assert_eq!(md.about.variable_naming_convention, None);
    let me = md.model_exchange.as_ref().unwrap();
    assert_eq!(me.model_identifier, "BouncingBall");
    assert!(me.can_not_use_memory_management_functions && me.can_get_and_set_fmu_state && me.can_serialize_fmu_state);
    assert!(!me.provides_directional_derivative && !me.needs_execution_tool && !me.completed_integrator_step_not_needed);
    assert_eq!(me.source_files, ["all.c"]);
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(
        *cs,
        CoSimulation {
            model_identifier: "BouncingBall".into(),
            can_handle_variable_communication_step_size: true,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            source_files: vec!["all.c".into()],
            ..CoSimulation::default()
        }
    );
    assert_eq!(
        md.unit_definitions,
        [
            Unit { name: "m".into(), base_unit: Some(BaseUnit { m: 1, ..BaseUnit::default() }), display_units: vec![] },
            Unit { name: "m/s".into(), base_unit: Some(BaseUnit { m: 1, s: -1, ..BaseUnit::default() }), display_units: vec![] },
            Unit { name: "m/s2".into(), base_unit: Some(BaseUnit { m: 1, s: -2, ..BaseUnit::default() }), display_units: vec![] },
        ]
    );
    let types: Vec<(&str, Option<&str>, Option<&str>)> = md
        .type_definitions
        .iter()
        .map(|t| match &t.kind {
            SimpleTypeKind::Real(r) => (t.name.as_str(), r.quantity.as_deref(), r.unit.as_deref()),
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(types, [("Position", Some("Position"), Some("m")), ("Velocity", Some("Velocity"), Some("m/s")), ("Acceleration", Some("Acceleration"), Some("m/s2"))]);
    assert_eq!(
        md.log_categories,
        [
            Category { name: "logEvents".into(), description: Some("Log events".into()) },
            Category { name: "logStatusError".into(), description: Some("Log error messages".into()) },
        ]
    );
    assert_eq!(md.default_experiment, Some(DefaultExperiment { start_time: Some(0.0), stop_time: Some(3.0), tolerance: None, step_size: Some(1e-2) }));
    check_rows(
        &md,
        &[
            ("time", 0, Independent, Continuous, None, T::Real, None),
            ("h", 1, Output, Continuous, Some(Initial::Exact), T::Real, Some("1")),
            ("der(h)", 2, Local, Continuous, Some(Initial::Calculated), T::Real, None),
            ("v", 3, Output, Continuous, Some(Initial::Exact), T::Real, Some("0")),
            ("der(v)", 4, Local, Continuous, Some(Initial::Calculated), T::Real, None),
            ("g", 5, Parameter, Fixed, Some(Initial::Exact), T::Real, Some("-9.81")),
            ("e", 6, Parameter, Tunable, Some(Initial::Exact), T::Real, Some("0.7")),
            // no causality attribute: local by default
            ("v_min", 7, Local, Constant, None, T::Real, Some("0.1")),
        ],
    );
    let v = &md.model_variables;
    assert_eq!(v[0].description.as_deref(), Some("Simulation time"));
    assert_eq!(real(&v[1]).reinit, Some(true));
    assert_eq!(real(&v[1]).declared_type.as_deref(), Some("Position"));
    assert_eq!(real(&v[2]).derivative, Some(2));
    assert_eq!(real(&v[4]).derivative, Some(4));
    assert_eq!(real(&v[4]).declared_type.as_deref(), Some("Acceleration"));
    assert_eq!((real(&v[6]).attributes.min, real(&v[6]).attributes.max), (Some(0.5), Some(1.0)));
    assert_eq!(real(&v[6]).declared_type, None);
    assert_eq!(real(&v[3]).attributes.unit, None);
    // units through the declared types
    assert_eq!(md.unit_of(&v[1]), Some("m"));
    assert_eq!(md.unit_of(&v[3]), Some("m/s"));
    assert_eq!(md.unit_of(&v[5]), Some("m/s2"));
    assert_eq!(md.unit_of(&v[6]), None);
    // the table of defaults: v_min is a constant local, so exact
    assert_eq!(v[7].initial_or_default(), Some(Initial::Exact));
    assert_eq!(v[0].initial_or_default(), None);
    assert_eq!(
        md.model_structure,
        ModelStructure {
            outputs: vec![unknown(2, Some(&[]), None), unknown(4, Some(&[]), None)],
            derivatives: vec![unknown(3, Some(&[4]), Some(&[K::Constant])), unknown(5, Some(&[6]), Some(&[K::Constant]))],
            initial_unknowns: vec![unknown(3, Some(&[4]), Some(&[K::Constant])), unknown(5, Some(&[6]), Some(&[K::Constant]))],
        }
    );
    assert_eq!(md.by_index(2).map(|v| v.name.as_str()), Some("h"));
}

#[test]
fn dahlquist() {
    let md = read(DAHLQUIST).unwrap();
    assert_eq!(md.model_name, "Dahlquist");
    assert_eq!(md.guid, "{221063D2-EF4A-45FE-B954-B5BFEEA9A59B}");
    assert_eq!(md.number_of_event_indicators, Some(0));
    assert!(md.unit_definitions.is_empty() && md.type_definitions.is_empty());
    assert_eq!(md.log_categories.len(), 2);
    assert_eq!(md.default_experiment, Some(DefaultExperiment { start_time: Some(0.0), stop_time: Some(10.0), tolerance: None, step_size: Some(0.1) }));
    check_rows(
        &md,
        &[
            ("time", 0, Independent, Continuous, None, T::Real, None),
            ("x", 1, Output, Continuous, Some(Initial::Exact), T::Real, Some("1")),
            ("der(x)", 2, Local, Continuous, Some(Initial::Calculated), T::Real, None),
            ("k", 3, Parameter, Fixed, Some(Initial::Exact), T::Real, Some("1")),
        ],
    );
    assert_eq!(md.model_variables[1].description.as_deref(), Some("the only state"));
    assert_eq!(real(&md.model_variables[2]).derivative, Some(2));
    assert_eq!(
        md.model_structure,
        ModelStructure {
            outputs: vec![unknown(2, Some(&[]), None)],
            derivatives: vec![unknown(3, Some(&[2]), Some(&[K::Fixed]))],
            initial_unknowns: vec![unknown(3, Some(&[2, 4]), Some(&[K::Dependent, K::Dependent]))],
        }
    );
}

#[test]
fn feedthrough_has_every_type_causality_and_variability() {
    let md = read(FEEDTHROUGH).unwrap();
    assert_eq!(md.model_name, "Feedthrough");
    assert_eq!(md.default_experiment, Some(DefaultExperiment { stop_time: Some(2.0), ..DefaultExperiment::default() }));
    assert_eq!(
        md.type_definitions,
        [SimpleType {
            name: "Option".into(),
            description: None,
            kind: SimpleTypeKind::Enumeration(EnumerationType {
                quantity: None,
                items: vec![
                    Item { name: "Option 1".into(), value: 1, description: Some("First option".into()) },
                    Item { name: "Option 2".into(), value: 2, description: Some("Second option".into()) },
                ],
            }),
        }]
    );
    let calc = Some(Initial::Calculated);
    check_rows(
        &md,
        &[
            ("time", 0, Independent, Continuous, None, T::Real, None),
            ("Float64_fixed_parameter", 5, Parameter, Fixed, None, T::Real, Some("0")),
            ("Float64_tunable_parameter", 6, Parameter, Tunable, None, T::Real, Some("0")),
            ("Float64_continuous_input", 7, Input, Continuous, None, T::Real, Some("0")),
            ("Float64_continuous_output", 8, Output, Continuous, calc, T::Real, None),
            ("Float64_discrete_input", 9, Input, Discrete, None, T::Real, Some("0")),
            ("Float64_discrete_output", 10, Output, Discrete, calc, T::Real, None),
            ("Int32_input", 19, Input, Discrete, None, T::Integer, Some("0")),
            ("Int32_output", 20, Output, Discrete, calc, T::Integer, None),
            ("Boolean_input", 27, Input, Discrete, None, T::Boolean, Some("false")),
            ("Boolean_output", 28, Output, Discrete, calc, T::Boolean, None),
            ("String_input", 29, Input, Discrete, None, T::String, Some("Set me!")),
            ("String_output", 30, Output, Discrete, None, T::String, None),
            ("Enumeration_input", 33, Input, Discrete, None, T::Enumeration, Some("1")),
            ("Enumeration_output", 34, Output, Discrete, calc, T::Enumeration, None),
        ],
    );
    for v in &md.model_variables[13..] {
        let VariableKind::Enumeration(e) = &v.kind else { panic!("{v:?}") };
        assert_eq!(e.declared_type, "Option");
    }
    let pairs = [(5, 4), (7, 6), (9, 8), (11, 10), (13, 12), (15, 14)];
    let expected: Vec<Unknown> = pairs.iter().map(|&(o, i)| unknown(o, Some(&[i]), Some(&[K::Constant]))).collect();
    assert_eq!(md.model_structure.outputs, expected);
    assert_eq!(md.model_structure.initial_unknowns, expected);
    assert!(md.model_structure.derivatives.is_empty());
}

#[test]
fn stair_has_an_integer_output_and_no_initial_unknowns() {
    let md = read(STAIR).unwrap();
    assert_eq!(md.model_name, "Stair");
    check_rows(
        &md,
        &[
            ("time", 0, Independent, Continuous, None, T::Real, None),
            ("counter", 1, Output, Discrete, Some(Initial::Exact), T::Integer, Some("1")),
        ],
    );
    let VariableKind::Integer(i) = &md.model_variables[1].kind else { panic!() };
    assert_eq!((i.attributes.min, i.attributes.max), (None, Some(10)));
    assert_eq!(md.model_variables[1].description.as_deref(), Some("counts the seconds"));
    // `<Unknown index="2"/>`: no dependencies attribute at all
    assert_eq!(md.model_structure, ModelStructure { outputs: vec![unknown(2, None, None)], ..ModelStructure::default() });
}

#[test]
fn van_der_pol_provides_directional_derivatives() {
    let md = read(VAN_DER_POL).unwrap();
    assert_eq!(md.model_name, "Van der Pol oscillator");
    assert_eq!(md.co_simulation.as_ref().unwrap().model_identifier, "VanDerPol");
    assert!(md.co_simulation.as_ref().unwrap().provides_directional_derivative);
    assert!(md.model_exchange.as_ref().unwrap().provides_directional_derivative);
    check_rows(
        &md,
        &[
            ("time", 0, Independent, Continuous, None, T::Real, None),
            ("x0", 1, Output, Continuous, Some(Initial::Exact), T::Real, Some("2")),
            ("der(x0)", 2, Local, Continuous, Some(Initial::Calculated), T::Real, None),
            ("x1", 3, Output, Continuous, Some(Initial::Exact), T::Real, Some("0")),
            ("der(x1)", 4, Local, Continuous, Some(Initial::Calculated), T::Real, None),
            ("mu", 5, Parameter, Fixed, Some(Initial::Exact), T::Real, Some("1")),
        ],
    );
    let dd = [K::Dependent, K::Dependent];
    assert_eq!(
        md.model_structure,
        ModelStructure {
            outputs: vec![unknown(2, Some(&[]), None), unknown(4, Some(&[]), None)],
            derivatives: vec![unknown(3, Some(&[4]), Some(&[K::Constant])), unknown(5, Some(&[2, 4]), Some(&dd))],
            initial_unknowns: vec![
                unknown(3, Some(&[4]), Some(&[K::Constant])),
                unknown(5, Some(&[2, 4, 6]), Some(&[K::Dependent, K::Dependent, K::Dependent])),
            ],
        }
    );
}

#[test]
fn every_reference_fmu_reads_back_as_written_after_writing() {
    for (name, xml) in ALL {
        let md = read(xml).unwrap_or_else(|e| panic!("{name}: {e}"));
        let text = write(&md);
        let again = read(&text).unwrap_or_else(|e| panic!("{name}: the written XML does not read: {e}\n{text}"));
        assert_eq!(again, md, "{name}");
        // writing is deterministic and a fixed point after one round
        assert_eq!(write(&again), text, "{name}");
    }
}

#[test]
fn the_version_is_read_without_the_rest() {
    for (name, xml) in ALL {
        assert_eq!(fmi_schema::fmi_version(xml).unwrap().as_deref(), Some("2.0"), "{name}");
    }
    assert_eq!(fmi_schema::fmi_version(r#"<fmiModelDescription fmiVersion="3.0" broken"#).ok(), None);
    assert_eq!(fmi_schema::fmi_version(r#"<?xml version="1.0"?><fmiModelDescription fmiVersion="3.0">"#).unwrap().as_deref(), Some("3.0"));
    assert_eq!(fmi_schema::fmi_version("<fmiModelDescription/>").unwrap(), None);
}

#[test]
fn a_byte_order_mark_and_crlf_line_ends_change_nothing() {
    // Windows tools write both; lines still count from the first line.
    let crlf = format!("\u{feff}{}", BOUNCING_BALL.replace('\n', "\r\n"));
    assert_eq!(read(&crlf).unwrap(), read(BOUNCING_BALL).unwrap());
    let broken = crlf.replacen(r#"name="h" valueReference="1""#, r#"name="h""#, 1);
    let line = BOUNCING_BALL[..BOUNCING_BALL.find(r#"name="h""#).unwrap()].matches('\n').count() + 1;
    assert!(matches!(read(&broken).unwrap_err(), fmi_schema::Error::MissingAttribute { line: l, .. } if l == line));
}
