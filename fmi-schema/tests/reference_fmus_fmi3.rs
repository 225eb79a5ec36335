//! The FMI 3.0 model descriptions of the Modelica Association's Reference FMUs
//! (tests/data/fmi3, copied from the Reference-FMUs sources, BSD-2-Clause)
//! read exactly as written in the files (the expected values below are
//! transcribed by hand from the XML files), and each reads back equal after
//! being written.

use fmi_schema::fmi3::*;

const BOUNCING_BALL: &str = include_str!("data/fmi3/BouncingBall.xml");
const DAHLQUIST: &str = include_str!("data/fmi3/Dahlquist.xml");
const FEEDTHROUGH: &str = include_str!("data/fmi3/Feedthrough.xml");
const STAIR: &str = include_str!("data/fmi3/Stair.xml");
const STATE_SPACE: &str = include_str!("data/fmi3/StateSpace.xml");
const VAN_DER_POL: &str = include_str!("data/fmi3/VanDerPol.xml");
const ALL: [(&str, &str); 6] = [
    ("BouncingBall", BOUNCING_BALL),
    ("Dahlquist", DAHLQUIST),
    ("Feedthrough", FEEDTHROUGH),
    ("Stair", STAIR),
    ("StateSpace", STATE_SPACE),
    ("VanDerPol", VAN_DER_POL),
];

fn float(v: &Variable) -> &FloatVariable {
    match &v.kind {
        VariableKind::Float(f) => f,
        other => panic!("{} is {other:?}", v.name),
    }
}

fn unknown(vr: u32, deps: Option<&[u32]>, kinds: Option<&[DependencyKind]>) -> Unknown {
    Unknown { value_reference: vr, dependencies: deps.map(<[u32]>::to_vec), dependencies_kind: kinds.map(<[DependencyKind]>::to_vec) }
}

use DependencyKind as K;

#[test]
fn every_description_reads_and_writes_back_equal() {
    for (name, xml) in ALL {
        let md = read(xml).unwrap_or_else(|e| panic!("{name}: {e}"));
        let again = write(&md);
        assert_eq!(read(&again).unwrap_or_else(|e| panic!("{name} written: {e}\n{again}")), md, "{name}");
        // The writer is stable: writing what it wrote gives the same text.
        assert_eq!(write(&read(&again).unwrap()), again, "{name}");
    }
}

#[test]
fn bouncing_ball() {
    let md = read(BOUNCING_BALL).unwrap();
    assert_eq!((md.fmi_version.as_str(), md.model_name.as_str()), ("3.0", "BouncingBall"));
    assert_eq!(md.instantiation_token, "{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}");
    assert_eq!(
        md.model_exchange,
        Some(ModelExchange { model_identifier: "BouncingBall".into(), can_get_and_set_fmu_state: true, can_serialize_fmu_state: true, ..ModelExchange::default() })
    );
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(
        *cs,
        CoSimulation {
            model_identifier: "BouncingBall".into(),
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            can_handle_variable_communication_step_size: true,
            provides_intermediate_update: true,
            might_return_early_from_do_step: true,
            can_return_early_after_intermediate_update: true,
            fixed_internal_step_size: Some(1e-3),
            has_event_mode: true,
            ..CoSimulation::default()
        }
    );
    assert_eq!(md.unit_definitions.len(), 3);
    assert_eq!(md.unit_definitions[0].name, "m");
    assert_eq!(md.unit_definitions[0].base_unit, Some(BaseUnit { m: 1, ..BaseUnit::default() }));
    assert_eq!(md.unit_definitions[0].display_units, [DisplayUnit { name: "ft".into(), factor: 3.280839895, offset: 0.0 }]);
    let types: Vec<(&str, VarType, Option<&str>)> = md
        .type_definitions
        .iter()
        .map(|t| match &t.kind {
            TypeDefinitionKind::Float(r) => (t.name.as_str(), t.var_type, r.unit.as_deref()),
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(types, [("Position", VarType::Float64, Some("m")), ("Velocity", VarType::Float64, Some("m/s")), ("Acceleration", VarType::Float64, Some("m/s2"))]);
    assert_eq!(md.default_experiment, Some(DefaultExperiment { start_time: Some(0.0), stop_time: Some(3.0), tolerance: None, step_size: Some(1e-2) }));
    let rows: Vec<(&str, u32, Causality, Variability, Option<Initial>)> =
        md.model_variables.iter().map(|v| (v.name.as_str(), v.value_reference, v.causality, v.variability, v.initial)).collect();
    use Causality::*;
    use Variability::*;
    assert_eq!(
        rows,
        [
            ("time", 0, Independent, Continuous, None),
            ("h", 1, Output, Continuous, Some(Initial::Exact)),
            ("der(h)", 2, Local, Continuous, Some(Initial::Calculated)),
            ("v", 3, Output, Continuous, Some(Initial::Exact)),
            ("der(v)", 4, Local, Continuous, Some(Initial::Calculated)),
            ("g", 5, Parameter, Fixed, Some(Initial::Exact)),
            ("e", 6, Parameter, Tunable, Some(Initial::Exact)),
            // no causality: local; no variability: continuous (a Float64)
            ("v_min", 7, Local, Constant, None),
        ]
    );
    let v = &md.model_variables;
    assert_eq!(float(&v[1]).start.as_deref(), Some(&[1.0][..]));
    assert_eq!(float(&v[1]).reinit, Some(true));
    assert_eq!(v[1].intermediate_update, Some(true));
    assert_eq!(v[1].declared_type.as_deref(), Some("Position"));
    assert_eq!(float(&v[2]).derivative, Some(1));
    assert_eq!(float(&v[5]).start.as_deref(), Some(&[-9.81][..]));
    assert_eq!((float(&v[6]).attributes.min, float(&v[6]).attributes.max), (Some(0.5), Some(1.0)));
    assert_eq!(float(&v[0]).start, None);
    assert_eq!(md.unit_of(&v[1]), Some("m"));
    assert_eq!(md.unit_of(&v[6]), None);
    assert_eq!(v[7].initial_or_default(), Some(Initial::Exact));
    assert_eq!(v[0].initial_or_default(), None);
    assert_eq!(
        md.model_structure,
        ModelStructure {
            outputs: vec![unknown(1, Some(&[]), None), unknown(3, Some(&[]), None)],
            continuous_state_derivatives: vec![unknown(2, Some(&[3]), Some(&[K::Constant])), unknown(4, Some(&[5]), Some(&[K::Constant]))],
            initial_unknowns: vec![unknown(2, Some(&[3]), Some(&[K::Constant])), unknown(4, Some(&[5]), Some(&[K::Constant]))],
            event_indicators: vec![unknown(1, None, None)],
        }
    );
}

#[test]
fn feedthrough_has_a_variable_of_every_type() {
    let md = read(FEEDTHROUGH).unwrap();
    let types: Vec<VarType> = md.model_variables.iter().map(|v| v.var_type).collect();
    use VarType::*;
    assert_eq!(
        types,
        [
            Float64, Float32, Float32, Float32, Float32, Float64, Float64, Float64, Float64, Float64, Float64, Int8, Int8, UInt8, UInt8, Int16,
            Int16, UInt16, UInt16, Int32, Int32, UInt32, UInt32, Int64, Int64, UInt64, UInt64, Boolean, Boolean, String, String, Binary, Binary,
            Enumeration, Enumeration
        ]
    );
    let by = |name: &str| md.variable(name).unwrap_or_else(|| panic!("{name}"));
    // Float32 without variability: continuous; with: as written.
    assert_eq!(by("Float32_continuous_input").variability, Variability::Continuous);
    assert_eq!(by("Float32_discrete_input").variability, Variability::Discrete);
    // Integers default to discrete.
    assert_eq!(by("Int8_input").variability, Variability::Discrete);
    assert_eq!(by("Int8_input").initial_or_default(), Some(Initial::Exact));
    assert_eq!(by("Int8_output").initial_or_default(), Some(Initial::Calculated));
    match &by("UInt64_input").kind {
        VariableKind::Integer(i) => assert_eq!(i.start.as_deref(), Some(&[0][..])),
        other => panic!("{other:?}"),
    }
    assert_eq!(by("Boolean_input").kind, VariableKind::Boolean(Some(vec![false])));
    assert_eq!(by("String_input").kind, VariableKind::String(vec!["Set me!".into()]));
    assert_eq!(by("String_output").kind, VariableKind::String(vec![]));
    assert_eq!(by("Binary_input").kind, VariableKind::Binary(vec!["666f6f".into()], BinaryAttributes::default()));
    let e = by("Enumeration_input");
    assert_eq!(e.declared_type.as_deref(), Some("Option"));
    assert_eq!(e.kind, VariableKind::Enumeration(IntegerVariable { attributes: IntegerAttributes::default(), start: Some(vec![1]) }));
    let TypeDefinitionKind::Enumeration(option) = &md.type_definition("Option").unwrap().kind else { panic!() };
    assert_eq!(option.items.iter().map(|i| (i.name.as_str(), i.value)).collect::<Vec<_>>(), [("Option 1", 1), ("Option 2", 2)]);
    assert_eq!(md.model_structure.outputs.len(), 16);
    assert_eq!(md.model_structure.outputs[15], unknown(34, Some(&[33]), Some(&[K::Constant])));
    assert_eq!(md.default_experiment.as_ref().unwrap().step_size, None);
}

#[test]
fn state_space_arrays_have_dimensions_and_list_starts() {
    let md = read(STATE_SPACE).unwrap();
    let m = md.variable("m").unwrap();
    assert_eq!((m.causality, m.variability, m.var_type), (Causality::StructuralParameter, Variability::Tunable, VarType::UInt64));
    let a = md.variable("A").unwrap();
    assert_eq!(a.dimensions, [Dimension { start: None, value_reference: Some(2) }, Dimension { start: None, value_reference: Some(2) }]);
    assert_eq!(float(a).start.as_deref(), Some(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0][..]));
    let u = md.variable("u").unwrap();
    assert_eq!((u.causality, float(u).start.as_deref()), (Causality::Input, Some(&[1.0, 2.0, 3.0][..])));
}

#[test]
fn dahlquist_stair_and_van_der_pol() {
    let d = read(DAHLQUIST).unwrap();
    assert_eq!(d.model_structure.initial_unknowns, [unknown(2, Some(&[1, 3]), Some(&[K::Dependent, K::Dependent]))]);
    let s = read(STAIR).unwrap();
    let counter = s.variable("counter").unwrap();
    assert_eq!((counter.var_type, counter.variability), (VarType::Int32, Variability::Discrete));
    assert_eq!(counter.kind, VariableKind::Integer(IntegerVariable { attributes: IntegerAttributes { quantity: None, min: None, max: Some(10) }, start: Some(vec![1]) }));
    // An <Output> without dependencies: may depend on everything.
    assert_eq!(s.model_structure.outputs, [unknown(1, None, None)]);
    let v = read(VAN_DER_POL).unwrap();
    assert_eq!(v.model_name, "van der Pol oscillator");
    assert!(v.co_simulation.as_ref().unwrap().provides_directional_derivatives && v.co_simulation.as_ref().unwrap().provides_adjoint_derivatives);
}

/// Each bad variant of a valid file, and the message it must give.
#[test]
fn bad_descriptions_are_refused_naming_line_element_and_attribute() {
    let cases: [(&str, &str, &str); 9] = [
        (r#"fmiVersion="3.0""#, r#"fmiVersion="2.0""#, r#"fmiVersion "2.0" is not FMI 3.0"#),
        (r#"instantiationToken="{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}""#, "", "the required attribute `instantiationToken` is missing"),
        (r#"causality="independent" variability="continuous" description="Simulation time""#, r#"causality="local""#, "0 variables have causality=\"independent\""),
        (r#"name="g" valueReference="5""#, r#"name="g" valueReference="3""#, r#"valueReference 3 is also that of "v""#),
        (r#"declaredType="Position" start="1""#, r#"declaredType="Place" start="1""#, r#"declaredType="Place" is not the name of a type definition"#),
        (r#"<Output valueReference="1" dependencies=""/>"#, r#"<Output valueReference="9" dependencies=""/>"#, r#"valueReference="9" is not the value reference of a variable"#),
        (r#"<Output valueReference="3" dependencies=""/>"#, r#"<Output valueReference="5" dependencies=""/>"#, r#"valueReference 5 is "g", a parameter, not an output"#),
        (r#"dependencies="5" dependenciesKind="constant"/>
    <InitialUnknown"#, r#"dependencies="5" dependenciesKind="constant fixed"/>
    <InitialUnknown"#, "1 dependencies but 2 dependenciesKind"),
        (r#"start="-9.81""#, r#"start="-9.81x""#, r#"start="-9.81x" is not a space-separated list of numbers (xs:double)"#),
    ];
    for (from, to, message) in cases {
        assert!(BOUNCING_BALL.contains(from), "{from}");
        let bad = BOUNCING_BALL.replacen(from, to, 1);
        let err = read(&bad).unwrap_err().to_string();
        assert!(err.contains(message), "{from} -> {to}: {err}");
    }
    // An integer outside its type's range.
    let err = read(&FEEDTHROUGH.replace(r#"<UInt8 name="UInt8_input" valueReference="13" causality="input" start="0"/>"#, r#"<UInt8 name="UInt8_input" valueReference="13" causality="input" start="300"/>"#))
        .unwrap_err()
        .to_string();
    assert!(err.contains(r#"UInt8 "UInt8_input": start="300" is not a space-separated list of integers of type UInt8 (0..=255)"#), "{err}");
    let err = read(&FEEDTHROUGH.replace(r#"<Enumeration name="Enumeration_input" declaredType="Option""#, r#"<Enumeration name="Enumeration_input""#)).unwrap_err().to_string();
    assert!(err.contains("`declaredType` is missing"), "{err}");
    let err = read(&FEEDTHROUGH.replace(r#"<Start value="666f6f"/>"#, r#"<Start value="66f"/>"#)).unwrap_err().to_string();
    assert!(err.contains(r#"value="66f" is not hexadecimal bytes"#), "{err}");
    // The version dispatch of the crate root.
    assert_eq!(fmi_schema::fmi_version(BOUNCING_BALL).unwrap().as_deref(), Some("3.0"));
    assert!(fmi_schema::fmi2::read(BOUNCING_BALL).unwrap_err().to_string().contains("is not FMI 2.0"));
}
