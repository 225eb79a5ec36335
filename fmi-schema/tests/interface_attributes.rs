//! The attributes of the interface elements (`<CoSimulation>`,
//! `<ModelExchange>`) under the names and in the order of the standards:
//! FMI 2.0.4 sections 3.3.1 and 4.3.1 (`fmi2ModelDescription.xsd`), FMI 3.0
//! sections 2.4.2 and 4.3.1 (`fmi3InterfaceType` and `<CoSimulation>` of
//! `fmi3ModelDescription.xsd`). The reader and the writer take their names
//! from one list, so a round trip cannot see a misspelt or swapped name; the
//! names and values here are typed in from the standards.

use fmi_schema::{fmi2, fmi3};

fn fmi2_doc(element: &str, attribute: &str, value: &str) -> String {
    format!(r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><{element} modelIdentifier="m" {attribute}="{value}"/></fmiModelDescription>"#)
}

fn fmi3_doc(attribute: &str, value: &str) -> String {
    format!(
        r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t"><CoSimulation modelIdentifier="m" {attribute}="{value}"/>
        <ModelVariables><Float64 name="time" valueReference="0" causality="independent"/></ModelVariables></fmiModelDescription>"#
    )
}

/// The start tag of `element` in `xml`.
fn tag<'a>(xml: &'a str, element: &str) -> &'a str {
    let start = xml.find(&format!("<{element} ")).unwrap_or_else(|| panic!("no <{element}> in {xml}"));
    &xml[start..start + xml[start..].find('>').unwrap()]
}

/// The attribute names of a start tag, in order.
fn names(tag: &str) -> Vec<&str> {
    tag.split_whitespace().skip(1).map(|a| a.split('=').next().unwrap()).collect()
}

#[test]
fn each_fmi2_co_simulation_attribute_sets_its_own_field() {
    let cs = |f: fn(&mut fmi2::CoSimulation)| {
        let mut c = fmi2::CoSimulation { model_identifier: "m".into(), ..Default::default() };
        f(&mut c);
        c
    };
    let cases: [(&str, &str, fmi2::CoSimulation); 10] = [
        ("needsExecutionTool", "true", cs(|c| c.needs_execution_tool = true)),
        ("canHandleVariableCommunicationStepSize", "true", cs(|c| c.can_handle_variable_communication_step_size = true)),
        ("canInterpolateInputs", "true", cs(|c| c.can_interpolate_inputs = true)),
        ("maxOutputDerivativeOrder", "2", cs(|c| c.max_output_derivative_order = 2)),
        ("canRunAsynchronuously", "true", cs(|c| c.can_run_asynchronuously = true)),
        ("canBeInstantiatedOnlyOncePerProcess", "true", cs(|c| c.can_be_instantiated_only_once_per_process = true)),
        ("canNotUseMemoryManagementFunctions", "true", cs(|c| c.can_not_use_memory_management_functions = true)),
        ("canGetAndSetFMUstate", "true", cs(|c| c.can_get_and_set_fmu_state = true)),
        ("canSerializeFMUstate", "true", cs(|c| c.can_serialize_fmu_state = true)),
        ("providesDirectionalDerivative", "true", cs(|c| c.provides_directional_derivative = true)),
    ];
    for (attribute, value, expected) in cases {
        let md = fmi2::read(&fmi2_doc("CoSimulation", attribute, value)).unwrap();
        assert_eq!(md.co_simulation.as_ref(), Some(&expected), "{attribute}=\"{value}\"");
    }
}

#[test]
fn each_fmi2_model_exchange_attribute_sets_its_own_field() {
    let me = |f: fn(&mut fmi2::ModelExchange)| {
        let mut m = fmi2::ModelExchange { model_identifier: "m".into(), ..Default::default() };
        f(&mut m);
        m
    };
    let cases: [(&str, fmi2::ModelExchange); 7] = [
        ("needsExecutionTool", me(|m| m.needs_execution_tool = true)),
        ("completedIntegratorStepNotNeeded", me(|m| m.completed_integrator_step_not_needed = true)),
        ("canBeInstantiatedOnlyOncePerProcess", me(|m| m.can_be_instantiated_only_once_per_process = true)),
        ("canNotUseMemoryManagementFunctions", me(|m| m.can_not_use_memory_management_functions = true)),
        ("canGetAndSetFMUstate", me(|m| m.can_get_and_set_fmu_state = true)),
        ("canSerializeFMUstate", me(|m| m.can_serialize_fmu_state = true)),
        ("providesDirectionalDerivative", me(|m| m.provides_directional_derivative = true)),
    ];
    for (attribute, expected) in cases {
        let md = fmi2::read(&fmi2_doc("ModelExchange", attribute, "true")).unwrap();
        assert_eq!(md.model_exchange.as_ref(), Some(&expected), "{attribute}=\"true\"");
    }
}

#[test]
fn each_fmi3_co_simulation_attribute_sets_its_own_field() {
    let cs = |f: fn(&mut fmi3::CoSimulation)| {
        let mut c = fmi3::CoSimulation { model_identifier: "m".into(), ..Default::default() };
        f(&mut c);
        c
    };
    let cases: [(&str, &str, fmi3::CoSimulation); 16] = [
        ("needsExecutionTool", "true", cs(|c| c.needs_execution_tool = true)),
        ("canBeInstantiatedOnlyOncePerProcess", "true", cs(|c| c.can_be_instantiated_only_once_per_process = true)),
        ("canGetAndSetFMUState", "true", cs(|c| c.can_get_and_set_fmu_state = true)),
        ("canSerializeFMUState", "true", cs(|c| c.can_serialize_fmu_state = true)),
        ("providesDirectionalDerivatives", "true", cs(|c| c.provides_directional_derivatives = true)),
        ("providesAdjointDerivatives", "true", cs(|c| c.provides_adjoint_derivatives = true)),
        ("providesPerElementDependencies", "true", cs(|c| c.provides_per_element_dependencies = true)),
        ("canHandleVariableCommunicationStepSize", "true", cs(|c| c.can_handle_variable_communication_step_size = true)),
        ("fixedInternalStepSize", "0.5", cs(|c| c.fixed_internal_step_size = Some(0.5))),
        ("maxOutputDerivativeOrder", "2", cs(|c| c.max_output_derivative_order = 2)),
        ("recommendedIntermediateInputSmoothness", "3", cs(|c| c.recommended_intermediate_input_smoothness = 3)),
        ("providesIntermediateUpdate", "true", cs(|c| c.provides_intermediate_update = true)),
        ("mightReturnEarlyFromDoStep", "true", cs(|c| c.might_return_early_from_do_step = true)),
        ("canReturnEarlyAfterIntermediateUpdate", "true", cs(|c| c.can_return_early_after_intermediate_update = true)),
        ("hasEventMode", "true", cs(|c| c.has_event_mode = true)),
        ("providesEvaluateDiscreteStates", "true", cs(|c| c.provides_evaluate_discrete_states = true)),
    ];
    for (attribute, value, expected) in cases {
        let md = fmi3::read(&fmi3_doc(attribute, value)).unwrap();
        assert_eq!(md.co_simulation.as_ref(), Some(&expected), "{attribute}=\"{value}\"");
    }
}

/// The writer names every attribute as the schema does and in its order
/// (an `xs:sequence` of attributes is unordered in XML, but the order of the
/// standard's tables is what the packer's files have always had).
#[test]
fn interface_elements_are_written_with_the_standards_names_in_order() {
    let md2 = fmi2::ModelDescription {
        co_simulation: Some(fmi2::CoSimulation::default()),
        model_exchange: Some(fmi2::ModelExchange::default()),
        ..Default::default()
    };
    let xml2 = fmi2::write(&md2);
    assert_eq!(
        names(tag(&xml2, "CoSimulation")),
        [
            "modelIdentifier",
            "needsExecutionTool",
            "canHandleVariableCommunicationStepSize",
            "canInterpolateInputs",
            "maxOutputDerivativeOrder",
            "canRunAsynchronuously",
            "canBeInstantiatedOnlyOncePerProcess",
            "canNotUseMemoryManagementFunctions",
            "canGetAndSetFMUstate",
            "canSerializeFMUstate",
            "providesDirectionalDerivative",
        ]
    );
    assert_eq!(
        names(tag(&xml2, "ModelExchange")),
        [
            "modelIdentifier",
            "needsExecutionTool",
            "completedIntegratorStepNotNeeded",
            "canBeInstantiatedOnlyOncePerProcess",
            "canNotUseMemoryManagementFunctions",
            "canGetAndSetFMUstate",
            "canSerializeFMUstate",
            "providesDirectionalDerivative",
        ]
    );
    let md3 = fmi3::ModelDescription {
        co_simulation: Some(fmi3::CoSimulation { fixed_internal_step_size: Some(0.5), ..Default::default() }),
        ..Default::default()
    };
    let xml3 = fmi3::write(&md3);
    assert_eq!(
        names(tag(&xml3, "CoSimulation")),
        [
            "modelIdentifier",
            "needsExecutionTool",
            "canBeInstantiatedOnlyOncePerProcess",
            "canGetAndSetFMUState",
            "canSerializeFMUState",
            "providesDirectionalDerivatives",
            "providesAdjointDerivatives",
            "providesPerElementDependencies",
            "canHandleVariableCommunicationStepSize",
            "fixedInternalStepSize",
            "maxOutputDerivativeOrder",
            "recommendedIntermediateInputSmoothness",
            "providesIntermediateUpdate",
            "mightReturnEarlyFromDoStep",
            "canReturnEarlyAfterIntermediateUpdate",
            "hasEventMode",
            "providesEvaluateDiscreteStates",
        ]
    );
}

/// The root element's descriptive attributes (`About`, declared once for both
/// versions): each one read into its own field and written back under its
/// own name, in the order of the standards' tables (FMI 2.0.4 section 2.2.1,
/// FMI 3.0 section 2.4.1; names and order typed in from there).
#[test]
fn the_root_attributes_read_into_their_own_fields_and_are_written_in_the_standards_order() {
    let attributes = r#"description="d" author="a" version="v" copyright="c" license="l" generationTool="t" generationDateAndTime="2026-12-25T00:00:00Z" variableNamingConvention="structured""#;
    let expected = fmi2::About {
        description: Some("d".into()),
        author: Some("a".into()),
        version: Some("v".into()),
        copyright: Some("c".into()),
        license: Some("l".into()),
        generation_tool: Some("t".into()),
        generation_date_and_time: Some("2026-12-25T00:00:00Z".into()),
        variable_naming_convention: Some(fmi2::VariableNamingConvention::Structured),
    };
    let order = ["description", "author", "version", "copyright", "license", "generationTool", "generationDateAndTime", "variableNamingConvention"];
    let xml2 = format!(r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g" {attributes}/>"#);
    let md2 = fmi2::read(&xml2).unwrap();
    assert_eq!((md2.model_name.as_str(), md2.guid.as_str(), &md2.about), ("m", "g", &expected));
    let written2 = fmi2::write(&md2);
    let root2 = names(tag(&written2, "fmiModelDescription"));
    assert_eq!(root2[..3], ["fmiVersion", "modelName", "guid"]);
    assert_eq!(root2[3..11], order);
    assert!(tag(&written2, "fmiModelDescription").contains(r#"author="a""#), "{written2}");
    assert_eq!(fmi2::read(&written2).unwrap(), md2);

    let xml3 = format!(
        r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t0" {attributes}><ModelVariables><Float64 name="time" valueReference="0" causality="independent"/></ModelVariables></fmiModelDescription>"#
    );
    let md3 = fmi3::read(&xml3).unwrap();
    assert_eq!((md3.model_name.as_str(), md3.instantiation_token.as_str(), &md3.about), ("m", "t0", &expected));
    let written3 = fmi3::write(&md3);
    let root3 = names(tag(&written3, "fmiModelDescription"));
    assert_eq!(root3[..3], ["fmiVersion", "modelName", "instantiationToken"]);
    assert_eq!(root3[3..], order);
    assert!(tag(&written3, "fmiModelDescription").contains(r#"copyright="c""#), "{written3}");
    assert_eq!(fmi3::read(&written3).unwrap(), md3);
}
