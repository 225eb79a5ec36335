//! `modelDescription.xml` from a [`ModelSpec`], FMI 2.0 ([`model_description`])
//! and FMI 3.0 ([`model_description_fmi3`]), both co-simulation: a mapping of
//! the one declaration onto [`fmi_schema::fmi2`] or [`fmi_schema::fmi3`]
//! types, written by that crate's writer (the one writer of model
//! descriptions; the master reads them with the same crate).
//!
//! The GUID (FMI 2.0) and the instantiation token (FMI 3.0) are a hash of the
//! description itself, so they change exactly when the interface changes and
//! two builds of the same unit agree.
//!
//! FMI 3.0 beside 2.0: `Real` is written `Float64`, `Integer` `Int32`;
//! the description adds the independent variable `time` (FMI 3.0 requires
//! exactly one) with the value reference after the unit's last
//! ([`time_value_reference`]); `<ModelStructure>` names value references;
//! `canInterpolateInputs` has no FMI 3.0 counterpart: a unit that
//! interpolates inputs declares `providesIntermediateUpdate` and its
//! interpolated inputs ([`ModelSpec::interpolates`]) `intermediateUpdate`
//! (sampled in `fmi3DoStep`, see `abi/fmi3.rs`); early return and event mode
//! are declared not provided.
//!
//! Architecture invariant: pure function of the spec; no FFI, no I/O, no XML
//! syntax here (that is fmi-schema's).

use crate::spec::{Causality, ModelSpec, Start, VarSpec, Variability};
use fmi_schema::fmi2::{self, DependencyKind, Initial, Unknown, VariableKind};
use fmi_schema::fmi3;
use sha2::{Digest, Sha256};

/// SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) of the units our
/// units declare, for `<UnitDefinitions>`. Unknown units are declared without
/// a `<BaseUnit>`.
fn base_unit(unit: &str) -> Option<[i32; 8]> {
    // kg m s A K mol cd rad
    Some(match unit {
        "m" => [0, 1, 0, 0, 0, 0, 0, 0],
        "s" => [0, 0, 1, 0, 0, 0, 0, 0],
        "kg" => [1, 0, 0, 0, 0, 0, 0, 0],
        "K" => [0, 0, 0, 0, 1, 0, 0, 0],
        "rad" => [0, 0, 0, 0, 0, 0, 0, 1],
        "rad/s" => [0, 0, -1, 0, 0, 0, 0, 1],
        "rad/s2" => [0, 0, -2, 0, 0, 0, 0, 1],
        "m/s" => [0, 1, -1, 0, 0, 0, 0, 0],
        "m/s2" => [0, 1, -2, 0, 0, 0, 0, 0],
        "m2" => [0, 2, 0, 0, 0, 0, 0, 0],
        "m2/s" => [0, 2, -1, 0, 0, 0, 0, 0],
        "N" => [1, 1, -2, 0, 0, 0, 0, 0],
        "N.m" => [1, 2, -2, 0, 0, 0, 0, 0],
        "N/m" => [1, 0, -2, 0, 0, 0, 0, 0],
        "N.s/m" => [1, 0, -1, 0, 0, 0, 0, 0],
        "Pa" => [1, -1, -2, 0, 0, 0, 0, 0],
        "Pa.s" => [1, -1, -1, 0, 0, 0, 0, 0],
        "1/Pa" => [-1, 1, 2, 0, 0, 0, 0, 0],
        "W" => [1, 2, -3, 0, 0, 0, 0, 0],
        "J" => [1, 2, -2, 0, 0, 0, 0, 0],
        "kg.m2" => [1, 2, 0, 0, 0, 0, 0, 0],
        "kg/m3" => [1, -3, 0, 0, 0, 0, 0, 0],
        "J/(kg.K)" => [0, 2, -2, 0, -1, 0, 0, 0],
        "W/(m.K)" => [1, 1, -3, 0, -1, 0, 0, 0],
        "Hz" => [0, 0, -1, 0, 0, 0, 0, 0],
        "1" => [0; 8],
        _ => return None,
    })
}

/// `initial` where it differs from the default this exporter assumes for the
/// causality (`exact` for parameters, `calculated` otherwise), as written
/// before: inputs have none, locals with a start value are `exact`.
fn initial_attr(v: &VarSpec) -> Option<Initial> {
    let init = match v.causality {
        Causality::Parameter => Initial::Exact,
        Causality::Output | Causality::CalculatedParameter => Initial::Calculated,
        Causality::Local => match v.start {
            Start::Real(Some(_)) | Start::Integer(Some(_)) | Start::Boolean(Some(_)) | Start::String(Some(_)) => Initial::Exact,
            _ => Initial::Calculated,
        },
        Causality::Input | Causality::Independent => return None,
    };
    let default = match v.causality {
        Causality::Parameter => Initial::Exact,
        _ => Initial::Calculated,
    };
    (init != default).then_some(init)
}

/// The XML text of `spec`, with its GUID.
pub fn model_description(spec: &ModelSpec) -> Result<String, String> {
    Ok(model_description_and_guid(spec)?.0)
}

/// [`model_description`] and [`guid`] at the cost of one: the description is
/// written once, with the placeholder the GUID is the hash of, and the GUID
/// put in its place (what writing it again with the GUID would give: see
/// [`with_identity`]). The FMU's instantiation needs both (issue #33: the
/// crank train's description written four times was most of its start-up).
pub fn model_description_and_guid(spec: &ModelSpec) -> Result<(String, String), String> {
    spec.validate()?;
    let body = fmi2::write(&schema(spec, "{GUID}"));
    let guid = guid_of(&body);
    Ok((with_identity(&body, "guid", "{GUID}", &guid), guid))
}

/// `body` with the root element's attribute `name="placeholder"` made
/// `name="value"`. The root element is the first element written and the
/// writer escapes every `"` inside an attribute value, so the first
/// occurrence of ` name="placeholder"` is that attribute; `value` (a GUID or
/// token: hex digits, braces and dashes) needs no escaping.
fn with_identity(body: &str, name: &str, placeholder: &str, value: &str) -> String {
    body.replacen(&format!(" {name}=\"{placeholder}\""), &format!(" {name}=\"{value}\""), 1)
}

/// The GUID that [`model_description`] writes for `spec`.
pub fn guid(spec: &ModelSpec) -> Result<String, String> {
    spec.validate()?;
    Ok(guid_of(&fmi2::write(&schema(spec, "{GUID}"))))
}

fn guid_of(body: &str) -> String {
    let h = Sha256::digest(body.as_bytes());
    let hex: String = h.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// The root element's descriptive attributes, the same for both versions:
/// the spec's description and version, this packer as the generation tool,
/// flat variable names.
fn about(spec: &ModelSpec) -> fmi2::About {
    fmi2::About {
        description: Some(spec.description.clone()),
        version: Some(spec.version.clone()),
        generation_tool: Some(concat!("fmu-export ", env!("CARGO_PKG_VERSION")).to_string()),
        variable_naming_convention: Some(fmi2::VariableNamingConvention::Flat),
        ..Default::default()
    }
}

/// The model description of a (valid) `spec` with `guid`, as schema types.
pub fn schema(spec: &ModelSpec, guid: &str) -> fmi2::ModelDescription {
    let c = &spec.capabilities;
    let co_simulation = fmi2::CoSimulation {
        model_identifier: spec.model_identifier.clone(),
        needs_execution_tool: false,
        can_handle_variable_communication_step_size: c.can_handle_variable_communication_step_size,
        can_interpolate_inputs: c.can_interpolate_inputs,
        max_output_derivative_order: c.max_output_derivative_order,
        can_run_asynchronuously: false,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: c.can_get_and_set_fmu_state,
        can_serialize_fmu_state: c.can_serialize_fmu_state,
        provides_directional_derivative: c.provides_directional_derivative,
        source_files: Vec::new(),
    };
    let unit_definitions = unit_definitions(spec);
    let default_experiment = default_experiment(spec);
    let model_variables = spec.variables.iter().map(variable).collect();
    fmi2::ModelDescription {
        fmi_version: fmi2::FMI_VERSION.to_string(),
        model_name: spec.model_name.clone(),
        guid: guid.to_string(),
        about: about(spec),
        number_of_event_indicators: Some(0),
        co_simulation: Some(co_simulation),
        unit_definitions,
        default_experiment,
        model_variables,
        model_structure: structure(spec),
        ..fmi2::ModelDescription::default()
    }
}

/// Unit definitions (the same element in FMI 2.0 and 3.0): every distinct unit used, in first-use order.
fn unit_definitions(spec: &ModelSpec) -> Vec<fmi2::Unit> {
    let mut defs: Vec<fmi2::Unit> = Vec::new();
    for u in spec.variables.iter().filter_map(|v| v.unit.as_deref()) {
        if !defs.iter().any(|d| d.name == u) {
            defs.push(fmi2::Unit { name: u.to_string(), base_unit: base_unit(u).map(fmi2::BaseUnit::from_exponents), display_units: Vec::new() });
        }
    }
    defs
}

fn default_experiment(spec: &ModelSpec) -> Option<fmi2::DefaultExperiment> {
    spec.default_experiment.as_ref().map(|d| fmi2::DefaultExperiment {
        start_time: Some(d.start_time),
        stop_time: Some(d.stop_time),
        tolerance: None,
        step_size: Some(d.step_size),
    })
}

fn variable(v: &VarSpec) -> fmi2::ScalarVariable {
    let kind = match &v.start {
        Start::Real(start) => VariableKind::Real(fmi2::RealVariable {
            attributes: fmi2::RealAttributes { unit: v.unit.clone(), min: v.min, max: v.max, ..Default::default() },
            start: *start,
            ..fmi2::RealVariable::default()
        }),
        Start::Integer(start) => VariableKind::Integer(fmi2::IntegerVariable { start: *start, ..Default::default() }),
        Start::Boolean(start) => VariableKind::Boolean(fmi2::BooleanVariable { start: *start, ..Default::default() }),
        Start::String(start) => VariableKind::String(fmi2::StringVariable { start: start.clone(), ..Default::default() }),
    };
    fmi2::ScalarVariable {
        name: v.name.clone(),
        value_reference: v.vr.0,
        description: (!v.description.is_empty()).then(|| v.description.clone()),
        causality: v.causality,
        variability: v.variability,
        initial: initial_attr(v),
        can_handle_multiple_set_per_time_instant: None,
        kind,
    }
}

/// Model structure. Indices are 1-based positions in ModelVariables.
fn structure(spec: &ModelSpec) -> fmi2::ModelStructure {
    let index_of = |name: &str| spec.variables.iter().position(|v| v.name == name).map(|i| i as u32 + 1);
    let positions = |keep: &dyn Fn(&VarSpec) -> bool| -> Vec<u32> {
        spec.variables.iter().enumerate().filter(|(_, v)| keep(v)).map(|(i, _)| i as u32 + 1).collect()
    };
    let inputs = positions(&|v| v.causality == Causality::Input);
    let outputs: Vec<Unknown> = spec
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| {
            let deps: Vec<u32> = match &v.depends_on {
                Some(names) => names.iter().filter_map(|n| index_of(n)).collect(),
                None => inputs.clone(),
            };
            let kinds = (v.variability == Variability::Continuous && !deps.is_empty()).then(|| vec![DependencyKind::Dependent; deps.len()]);
            Unknown { index: i as u32 + 1, dependencies: Some(deps), dependencies_kind: kinds }
        })
        .collect();
    // Initial unknowns: outputs (initial = calculated) and calculated parameters.
    // Their initial values may depend on every input and exact parameter; even
    // outputs without feedthrough depend on the parameters at initialization.
    let initial_unknowns = if outputs.is_empty() {
        Vec::new()
    } else {
        let init_knowns = positions(&|v| matches!(v.causality, Causality::Input | Causality::Parameter));
        positions(&|v| matches!(v.causality, Causality::Output | Causality::CalculatedParameter))
            .into_iter()
            .map(|index| Unknown { index, dependencies: Some(init_knowns.clone()), dependencies_kind: None })
            .collect()
    };
    fmi2::ModelStructure { outputs, derivatives: Vec::new(), initial_unknowns }
}

/// The value reference of the independent variable `time` of the FMI 3.0
/// description: the one after the unit's last variable (`fmi3GetFloat64` of it
/// returns the instance's time).
pub fn time_value_reference(spec: &ModelSpec) -> u32 {
    spec.variables.len() as u32
}

/// The FMI 3.0 declaration is the FMI 2.0 one plus `time`, which must not be taken.
fn validate_fmi3(spec: &ModelSpec) -> Result<(), String> {
    spec.validate()?;
    if spec.find("time").is_some() {
        return Err("a variable is named `time`, the name of the FMI 3.0 independent variable".into());
    }
    Ok(())
}

/// The FMI 3.0 XML text of `spec`, with its instantiation token.
pub fn model_description_fmi3(spec: &ModelSpec) -> Result<String, String> {
    Ok(model_description_fmi3_and_token(spec)?.0)
}

/// [`model_description_fmi3`] and [`instantiation_token`] at the cost of one
/// (as [`model_description_and_guid`]).
pub fn model_description_fmi3_and_token(spec: &ModelSpec) -> Result<(String, String), String> {
    validate_fmi3(spec)?;
    let body = fmi3::write(&schema_fmi3(spec, "{TOKEN}"));
    let token = guid_of(&body);
    Ok((with_identity(&body, "instantiationToken", "{TOKEN}", &token), token))
}

/// The `instantiationToken` that [`model_description_fmi3`] writes for `spec`.
pub fn instantiation_token(spec: &ModelSpec) -> Result<String, String> {
    validate_fmi3(spec)?;
    Ok(guid_of(&fmi3::write(&schema_fmi3(spec, "{TOKEN}"))))
}

/// The FMI 3.0 model description of a (valid) `spec` with `token`, as schema types.
pub fn schema_fmi3(spec: &ModelSpec, token: &str) -> fmi3::ModelDescription {
    let c = &spec.capabilities;
    let co_simulation = fmi3::CoSimulation {
        model_identifier: spec.model_identifier.clone(),
        can_get_and_set_fmu_state: c.can_get_and_set_fmu_state,
        can_serialize_fmu_state: c.can_serialize_fmu_state,
        provides_directional_derivatives: c.provides_directional_derivative,
        can_handle_variable_communication_step_size: c.can_handle_variable_communication_step_size,
        max_output_derivative_order: c.max_output_derivative_order,
        // A unit that interpolates inputs samples them in intermediate update
        // mode (FMI 3.0 has no input derivatives; abi/fmi3.rs, fmi3DoStep).
        provides_intermediate_update: c.can_interpolate_inputs,
        ..fmi3::CoSimulation::default()
    };
    let time = fmi3::Variable {
        name: "time".into(),
        value_reference: time_value_reference(spec),
        description: Some("Simulation time".into()),
        causality: fmi3::Causality::Independent,
        variability: Variability::Continuous,
        initial: None,
        can_handle_multiple_set_per_time_instant: None,
        intermediate_update: None,
        previous: None,
        declared_type: None,
        clocks: None,
        dimensions: Vec::new(),
        var_type: fmi3::VarType::Float64,
        kind: fmi3::VariableKind::Float(fmi3::FloatVariable { attributes: fmi2::RealAttributes { unit: Some("s".into()), ..Default::default() }, ..Default::default() }),
    };
    let mut unit_definitions = unit_definitions(spec);
    if !unit_definitions.iter().any(|u| u.name == "s") {
        unit_definitions.push(fmi2::Unit { name: "s".into(), base_unit: base_unit("s").map(fmi2::BaseUnit::from_exponents), display_units: Vec::new() });
    }
    let model_variables = std::iter::once(time).chain(spec.variables.iter().map(|v| variable_fmi3(spec, v))).collect();
    // The FMI 2.0 structure, with value references for indices.
    let vr_of = |index: &u32| spec.variables[*index as usize - 1].vr.0;
    let unknown = |u: Unknown| fmi3::Unknown {
        value_reference: vr_of(&u.index),
        dependencies: u.dependencies.map(|d| d.iter().map(vr_of).collect()),
        dependencies_kind: u.dependencies_kind,
    };
    let s = structure(spec);
    fmi3::ModelDescription {
        fmi_version: fmi3::FMI_VERSION.to_string(),
        model_name: spec.model_name.clone(),
        instantiation_token: token.to_string(),
        about: about(spec),
        co_simulation: Some(co_simulation),
        unit_definitions,
        default_experiment: default_experiment(spec),
        model_variables,
        model_structure: fmi3::ModelStructure {
            outputs: s.outputs.into_iter().map(unknown).collect(),
            continuous_state_derivatives: Vec::new(),
            initial_unknowns: s.initial_unknowns.into_iter().map(unknown).collect(),
            event_indicators: Vec::new(),
        },
        ..fmi3::ModelDescription::default()
    }
}

/// A variable in FMI 3.0: `Real` as `Float64`, `Integer` as `Int32`; an
/// interpolated input ([`ModelSpec::interpolates`]) with `intermediateUpdate`.
fn variable_fmi3(spec: &ModelSpec, v: &VarSpec) -> fmi3::Variable {
    let (var_type, kind) = match &v.start {
        Start::Real(start) => (
            fmi3::VarType::Float64,
            fmi3::VariableKind::Float(fmi3::FloatVariable {
                attributes: fmi2::RealAttributes { unit: v.unit.clone(), min: v.min, max: v.max, ..Default::default() },
                start: start.map(|x| vec![x]),
                ..Default::default()
            }),
        ),
        Start::Integer(start) => (
            fmi3::VarType::Int32,
            fmi3::VariableKind::Integer(fmi3::IntegerVariable { start: start.map(|x| vec![x.into()]), ..Default::default() }),
        ),
        Start::Boolean(start) => (fmi3::VarType::Boolean, fmi3::VariableKind::Boolean(start.map(|b| vec![b]))),
        Start::String(start) => (fmi3::VarType::String, fmi3::VariableKind::String(start.iter().cloned().collect())),
    };
    fmi3::Variable {
        name: v.name.clone(),
        value_reference: v.vr.0,
        description: (!v.description.is_empty()).then(|| v.description.clone()),
        causality: fmi3::Causality::from_fmi2(v.causality),
        variability: v.variability,
        initial: initial_attr(v),
        can_handle_multiple_set_per_time_instant: None,
        intermediate_update: spec.interpolates(v).then_some(true),
        previous: None,
        declared_type: None,
        clocks: None,
        dimensions: Vec::new(),
        var_type,
        kind,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{declare_variables, real, string};

    declare_variables! {
        fn vars;
        X = real("x").input().start(0.0).unit("m");
        K = real("k").parameter().start(2.0).unit("N/m").min(0.0);
        FILE = string("file").parameter().start_str("a<b>&\"c\"");
        F = real("f").output().unit("N");
        S = real("s").output().unit("m").no_feedthrough();
    }

    fn spec() -> ModelSpec {
        ModelSpec::new("demo", "demo", "a demo", vars())
    }

    /// The descriptions written once with the GUID (token) spliced in are the
    /// descriptions written from the schema with the GUID (token) given: the
    /// definition, byte for byte, for a spec whose strings need escaping
    /// (`FILE`'s start value has quotes) and whose description is the
    /// placeholder itself. Caught: a splice that replaced every occurrence of
    /// the placeholder (the description `{GUID}` became the GUID).
    #[test]
    fn descriptions_written_once_equal_those_written_with_the_guid() {
        let mut odd = spec();
        odd.description = "{GUID} guid={GUID} instantiationToken=\"{TOKEN}\"".into();
        for s in [spec(), odd] {
            let (xml, g) = model_description_and_guid(&s).unwrap();
            assert_eq!(g, guid(&s).unwrap());
            assert_eq!(xml, fmi2::write(&schema(&s, &g)));
            let (xml3, t) = model_description_fmi3_and_token(&s).unwrap();
            assert_eq!(t, instantiation_token(&s).unwrap());
            assert_eq!(xml3, fmi3::write(&schema_fmi3(&s, &t)));
        }
    }

    #[test]
    fn structure_lists_outputs_with_their_dependencies() {
        let xml = model_description(&spec()).unwrap();
        // f (index 4) depends on every input: x (index 1); s (index 5) on none.
        assert!(xml.contains(r#"<Unknown index="4" dependencies="1" dependenciesKind="dependent"/>"#), "{xml}");
        assert!(xml.contains(r#"<Unknown index="5" dependencies=""/>"#), "{xml}");
        // Initial unknowns: both outputs, depending on the input and the parameters.
        assert!(xml.contains(r#"<Unknown index="4" dependencies="1 2 3"/>"#), "{xml}");
        assert!(xml.contains(r#"unit="N/m" min="0.0" start="2.0""#), "{xml}");
    }

    #[test]
    fn special_characters_are_escaped() {
        let xml = model_description(&spec()).unwrap();
        assert!(xml.contains("a&lt;b&gt;&amp;&quot;c&quot;"), "{xml}");
    }

    #[test]
    fn guid_is_stable_and_changes_with_the_interface() {
        let g1 = guid(&spec()).unwrap();
        assert_eq!(g1, guid(&spec()).unwrap());
        let mut other = spec();
        other.variables[1].start = Start::Real(Some(3.0));
        assert_ne!(g1, guid(&other).unwrap());
        assert!(model_description(&spec()).unwrap().contains(&g1));
    }

    #[test]
    fn the_written_xml_reads_back_as_the_schema_it_was_written_from() {
        declare_variables! {
            fn every_kind;
            T = real("t").tunable().start(1.5).unit("s").min(0.0).max(10.0).describe("tab\there, line\nbreak, 'quotes'");
            N = crate::integer("n").parameter().start_int(-3);
            ON = crate::boolean("on").input().start_bool(true);
            NAME = string("name").parameter().start_str("");
            L = real("l").start(2.0);
            C = real("c");
            Y = real("y").output().unit("weird unit").depends_on(&["on"]);
            B = crate::boolean("b").output();
        }
        let mut s = ModelSpec::new("every kind", "every_kind", "", every_kind());
        s.default_experiment = Some(crate::DefaultExperiment { start_time: 0.0, stop_time: 1e-3, step_size: 1e-7 });
        s.capabilities.provides_directional_derivative = true;
        s.capabilities.max_output_derivative_order = 2;
        for spec in [s, spec()] {
            let xml = model_description(&spec).unwrap();
            let read = fmi2::read(&xml).unwrap_or_else(|e| panic!("{e}\n{xml}"));
            assert_eq!(read, schema(&spec, &guid(&spec).unwrap()), "{xml}");
            assert_eq!(fmi2::write(&read), xml);
            // What the master relies on, read back through the schema.
            for (v, r) in spec.variables.iter().zip(&read.model_variables) {
                assert_eq!((r.name.as_str(), r.value_reference), (v.name.as_str(), v.vr.0));
                assert_eq!((r.causality, r.variability, r.var_type()), (v.causality, v.variability, v.var_type()));
                assert_eq!(read.unit_of(r), v.unit.as_deref());
                assert_eq!(r.description.as_deref().unwrap_or(""), v.description);
            }
            assert_eq!(read.co_simulation.as_ref().unwrap().model_identifier, spec.model_identifier);
        }
        let spec = ModelSpec::new("every kind", "every_kind", "", every_kind());
        let read = fmi2::read(&model_description(&spec).unwrap()).unwrap();
        // y depends on `on` (index 3); b (Boolean, not continuous) on every input, with no kinds.
        let outs = &read.model_structure.outputs;
        assert_eq!((outs[0].index, outs[0].dependencies.as_deref(), outs[0].dependencies_kind.as_deref()), (7, Some(&[3][..]), Some(&[DependencyKind::Dependent][..])));
        assert_eq!((outs[1].index, outs[1].dependencies.as_deref(), outs[1].dependencies_kind.as_deref()), (8, Some(&[3][..]), None));
        // l (a local with a start) is written `exact`; c (without) keeps the default.
        assert_eq!(read.model_variables[4].initial, Some(Initial::Exact));
        assert_eq!(read.model_variables[5].initial, None);
        assert_eq!(read.unit_definitions.iter().map(|u| (u.name.as_str(), u.base_unit.is_some())).collect::<Vec<_>>(), [("s", true), ("weird unit", false)]);
    }

    #[test]
    fn invalid_declarations_are_refused() {
        let mut s = spec();
        s.variables[0].start = Start::Real(None);
        assert!(model_description(&s).unwrap_err().contains("needs a start"));
        let mut s = spec();
        s.variables[3].depends_on = Some(vec!["k".into()]);
        assert!(model_description(&s).unwrap_err().contains("not an input"));
    }

    #[test]
    fn the_fmi3_description_reads_back_as_written_with_time_and_value_references() {
        let mut s = spec();
        s.default_experiment = Some(crate::DefaultExperiment { start_time: 0.0, stop_time: 1e-3, step_size: 1e-7 });
        s.capabilities.provides_directional_derivative = true;
        let xml = model_description_fmi3(&s).unwrap();
        let token = instantiation_token(&s).unwrap();
        let read = fmi3::read(&xml).unwrap_or_else(|e| panic!("{e}\n{xml}"));
        assert_eq!(read, schema_fmi3(&s, &token), "{xml}");
        assert_eq!(fmi3::write(&read), xml);
        assert_eq!(read.instantiation_token, token);
        // The FMI 3.0 token is not the FMI 2.0 GUID (the descriptions differ), and both are stable.
        assert_ne!(token, guid(&s).unwrap());
        assert_eq!(token, instantiation_token(&s).unwrap());
        // `time` is the independent variable, after the unit's value references.
        let time = read.variable("time").unwrap();
        assert_eq!((time.value_reference, time.causality, time.var_type), (5, fmi3::Causality::Independent, fmi3::VarType::Float64));
        assert_eq!(time_value_reference(&s), 5);
        for v in &s.variables {
            let r = read.variable(&v.name).unwrap();
            assert_eq!(r.value_reference, v.vr.0);
            assert_eq!(Some(r.causality), Some(fmi3::Causality::from_fmi2(v.causality)));
            assert_eq!(r.variability, v.variability);
            assert_eq!(read.unit_of(r), v.unit.as_deref());
        }
        assert_eq!(read.variable("x").unwrap().var_type, fmi3::VarType::Float64);
        assert_eq!(read.variable("file").unwrap().kind, fmi3::VariableKind::String(vec!["a<b>&\"c\"".into()]));
        // f (vr 3) depends on x (vr 0); s (vr 4) on nothing; initially both on x, k and file.
        let outs = &read.model_structure.outputs;
        assert_eq!((outs[0].value_reference, outs[0].dependencies.as_deref()), (3, Some(&[0][..])));
        assert_eq!((outs[1].value_reference, outs[1].dependencies.as_deref()), (4, Some(&[][..])));
        assert_eq!(read.model_structure.initial_unknowns[0].dependencies.as_deref(), Some(&[0, 1, 2][..]));
        let cs = read.co_simulation.as_ref().unwrap();
        assert!(cs.provides_directional_derivatives && cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state);
        assert!(!cs.might_return_early_from_do_step && !cs.can_return_early_after_intermediate_update && !cs.has_event_mode);
        assert!(read.unit_definitions.iter().any(|u| u.name == "s"));
    }

    #[test]
    fn every_type_maps_onto_its_fmi3_type() {
        declare_variables! {
            fn every_kind;
            R = real("r").input().start(1.5);
            N = crate::integer("n").parameter().start_int(-3);
            ON = crate::boolean("on").input().start_bool(true);
            NAME = string("name").parameter().start_str("");
        }
        let s = ModelSpec::new("kinds", "kinds", "", every_kind());
        let read = fmi3::read(&model_description_fmi3(&s).unwrap()).unwrap();
        let kinds: Vec<(&str, fmi3::VarType, fmi3::VariableKind)> = read.model_variables.iter().map(|v| (v.name.as_str(), v.var_type, v.kind.clone())).collect();
        use fmi3::{VarType as T, VariableKind as K};
        assert_eq!(kinds[2], ("n", T::Int32, K::Integer(fmi3::IntegerVariable { start: Some(vec![-3]), ..Default::default() })));
        assert_eq!(kinds[3], ("on", T::Boolean, K::Boolean(Some(vec![true]))));
        assert_eq!(kinds[4], ("name", T::String, K::String(vec![String::new()])));
        assert_eq!(kinds[1].1, T::Float64);
        // A unit variable named `time` cannot be exported as FMI 3.0 (but can as FMI 2.0).
        let mut s = spec();
        s.variables[3].name = "time".into();
        assert!(model_description_fmi3(&s).unwrap_err().contains("`time`"));
        assert!(model_description(&s).is_ok());
    }
}
