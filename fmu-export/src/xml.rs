//! `modelDescription.xml` (FMI 2.0, co-simulation) from a [`ModelSpec`]: a
//! mapping of the declaration onto [`fmi_schema::fmi2`] types, written by
//! [`fmi2::write`] (the one writer of model descriptions; the master reads
//! them with the same crate).
//!
//! The GUID is a hash of the description itself, so it changes exactly when
//! the interface changes and two builds of the same unit agree.
//!
//! Architecture invariant: pure function of the spec; no FFI, no I/O, no XML
//! syntax here (that is fmi-schema's).

use crate::spec::{Causality, ModelSpec, Start, VarSpec, Variability};
use fmi_schema::fmi2::{self, DependencyKind, Initial, Unknown, VariableKind};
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
    spec.validate()?;
    let body = fmi2::write(&schema(spec, "{GUID}"));
    let guid = guid_of(&body);
    Ok(fmi2::write(&schema(spec, &guid)))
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
    // Unit definitions: every distinct unit used, in first-use order.
    let mut unit_definitions: Vec<fmi2::Unit> = Vec::new();
    for u in spec.variables.iter().filter_map(|v| v.unit.as_deref()) {
        if !unit_definitions.iter().any(|d| d.name == u) {
            unit_definitions.push(fmi2::Unit {
                name: u.to_string(),
                base_unit: base_unit(u).map(fmi2::BaseUnit::from_exponents),
                display_units: Vec::new(),
            });
        }
    }
    let default_experiment = spec.default_experiment.as_ref().map(|d| fmi2::DefaultExperiment {
        start_time: Some(d.start_time),
        stop_time: Some(d.stop_time),
        tolerance: None,
        step_size: Some(d.step_size),
    });
    let model_variables = spec.variables.iter().map(variable).collect();
    fmi2::ModelDescription {
        fmi_version: fmi2::FMI_VERSION.to_string(),
        model_name: spec.model_name.clone(),
        guid: guid.to_string(),
        description: Some(spec.description.clone()),
        version: Some(spec.version.clone()),
        generation_tool: Some(concat!("fmu-export ", env!("CARGO_PKG_VERSION")).to_string()),
        variable_naming_convention: Some(fmi2::VariableNamingConvention::Flat),
        number_of_event_indicators: Some(0),
        co_simulation: Some(co_simulation),
        unit_definitions,
        default_experiment,
        model_variables,
        model_structure: structure(spec),
        ..fmi2::ModelDescription::default()
    }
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
}
