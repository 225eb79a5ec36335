//! Reading an FMI 2.0 model description from its XML text.

use super::*;
use crate::xml::{self, Element, BOOL, DOUBLE, INT, UINT};
use crate::Error;

const CAUSALITIES: &str = "parameter, calculatedParameter, input, output, local, independent";
const VARIABILITIES: &str = "constant, fixed, tunable, discrete, continuous";
const INITIALS: &str = "exact, approx, calculated";
const TYPE_ELEMENTS: [&str; 5] = ["Real", "Integer", "Boolean", "String", "Enumeration"];

/// Read an FMI 2.0 `modelDescription.xml`.
///
/// Refused, with an [`Error`] naming the line, element and attribute:
/// malformed XML; another root element; an `fmiVersion` other than 2.x; a
/// missing required attribute; a value that is not of its XML Schema type or
/// not one of its enumeration values (e.g. an unknown causality); a variable
/// or simple type without exactly one type element; `<ModelStructure>`
/// indices outside `1..=` the number of variables; a `dependenciesKind` list
/// whose length differs from `dependencies`.
pub fn read(xml: &str) -> Result<ModelDescription, Error> {
    let root = xml::parse(xml)?;
    if root.name != "fmiModelDescription" {
        return Err(Error::NotAModelDescription { found: root.name, line: root.line });
    }
    let version = root.attr("fmiVersion").unwrap_or("unknown");
    if !version.starts_with("2.") {
        return Err(Error::UnsupportedVersion { found: version.to_string(), expected: FMI_VERSION });
    }
    let mut md = ModelDescription {
        fmi_version: version.to_string(),
        model_name: root.required("modelName")?.to_string(),
        guid: root.required("guid")?.to_string(),
        description: root.string("description"),
        author: root.string("author"),
        version: root.string("version"),
        copyright: root.string("copyright"),
        license: root.string("license"),
        generation_tool: root.string("generationTool"),
        generation_date_and_time: root.string("generationDateAndTime"),
        variable_naming_convention: root.enumeration(
            "variableNamingConvention",
            VariableNamingConvention::from_xml,
            "flat, structured",
        )?,
        number_of_event_indicators: root.scalar("numberOfEventIndicators", &UINT)?,
        ..ModelDescription::default()
    };
    if let Some(e) = root.child("ModelExchange")? {
        md.model_exchange = Some(model_exchange(e)?);
    }
    if let Some(e) = root.child("CoSimulation")? {
        md.co_simulation = Some(co_simulation(e)?);
    }
    if let Some(e) = root.child("UnitDefinitions")? {
        md.unit_definitions = e.children_named("Unit").map(unit).collect::<Result<_, _>>()?;
    }
    if let Some(e) = root.child("TypeDefinitions")? {
        md.type_definitions = e.children_named("SimpleType").map(simple_type).collect::<Result<_, _>>()?;
    }
    if let Some(e) = root.child("LogCategories")? {
        md.log_categories = log_categories(e)?;
    }
    if let Some(e) = root.child("DefaultExperiment")? {
        md.default_experiment = Some(default_experiment(e)?);
    }
    if let Some(e) = root.child("ModelVariables")? {
        md.model_variables = e.children_named("ScalarVariable").map(scalar_variable).collect::<Result<_, _>>()?;
    }
    if let Some(e) = root.child("ModelStructure")? {
        let n = md.model_variables.len();
        let list = |name: &str| -> Result<Vec<Unknown>, Error> {
            match e.child(name)? {
                None => Ok(Vec::new()),
                Some(l) => l.children_named("Unknown").map(|u| unknown(u, n)).collect(),
            }
        };
        md.model_structure = ModelStructure {
            outputs: list("Outputs")?,
            derivatives: list("Derivatives")?,
            initial_unknowns: list("InitialUnknowns")?,
        };
    }
    Ok(md)
}

/// `<DefaultExperiment>` (the same element in FMI 3.0).
pub(crate) fn default_experiment(e: &Element) -> Result<DefaultExperiment, Error> {
    Ok(DefaultExperiment {
        start_time: e.scalar("startTime", &DOUBLE)?,
        stop_time: e.scalar("stopTime", &DOUBLE)?,
        tolerance: e.scalar("tolerance", &DOUBLE)?,
        step_size: e.scalar("stepSize", &DOUBLE)?,
    })
}

/// The `<Category>`s of `<LogCategories>` (the same elements in FMI 3.0).
pub(crate) fn log_categories(e: &Element) -> Result<Vec<Category>, Error> {
    e.children_named("Category")
        .map(|c| Ok(Category { name: c.required("name")?.to_string(), description: c.string("description") }))
        .collect()
}

fn source_files(e: &Element) -> Result<Vec<String>, Error> {
    match e.child("SourceFiles")? {
        None => Ok(Vec::new()),
        Some(s) => s.children_named("File").map(|f| f.required("name").map(str::to_string)).collect(),
    }
}

fn co_simulation(e: &Element) -> Result<CoSimulation, Error> {
    Ok(CoSimulation {
        model_identifier: e.required("modelIdentifier")?.to_string(),
        needs_execution_tool: e.flag("needsExecutionTool")?,
        can_handle_variable_communication_step_size: e.flag("canHandleVariableCommunicationStepSize")?,
        can_interpolate_inputs: e.flag("canInterpolateInputs")?,
        max_output_derivative_order: e.scalar("maxOutputDerivativeOrder", &UINT)?.unwrap_or(0),
        can_run_asynchronuously: e.flag("canRunAsynchronuously")?,
        can_be_instantiated_only_once_per_process: e.flag("canBeInstantiatedOnlyOncePerProcess")?,
        can_not_use_memory_management_functions: e.flag("canNotUseMemoryManagementFunctions")?,
        can_get_and_set_fmu_state: e.flag("canGetAndSetFMUstate")?,
        can_serialize_fmu_state: e.flag("canSerializeFMUstate")?,
        provides_directional_derivative: e.flag("providesDirectionalDerivative")?,
        source_files: source_files(e)?,
    })
}

fn model_exchange(e: &Element) -> Result<ModelExchange, Error> {
    Ok(ModelExchange {
        model_identifier: e.required("modelIdentifier")?.to_string(),
        needs_execution_tool: e.flag("needsExecutionTool")?,
        completed_integrator_step_not_needed: e.flag("completedIntegratorStepNotNeeded")?,
        can_be_instantiated_only_once_per_process: e.flag("canBeInstantiatedOnlyOncePerProcess")?,
        can_not_use_memory_management_functions: e.flag("canNotUseMemoryManagementFunctions")?,
        can_get_and_set_fmu_state: e.flag("canGetAndSetFMUstate")?,
        can_serialize_fmu_state: e.flag("canSerializeFMUstate")?,
        provides_directional_derivative: e.flag("providesDirectionalDerivative")?,
        source_files: source_files(e)?,
    })
}

/// A `<Unit>` of `<UnitDefinitions>` (the same element in FMI 3.0, whose `inverse` display units are not kept).
pub(crate) fn unit(e: &Element) -> Result<Unit, Error> {
    let base_unit = match e.child("BaseUnit")? {
        None => None,
        Some(b) => {
            let exp = |name: &'static str| Ok::<i32, Error>(b.scalar(name, &INT)?.unwrap_or(0));
            Some(BaseUnit {
                kg: exp("kg")?,
                m: exp("m")?,
                s: exp("s")?,
                a: exp("A")?,
                k: exp("K")?,
                mol: exp("mol")?,
                cd: exp("cd")?,
                rad: exp("rad")?,
                factor: b.scalar("factor", &DOUBLE)?.unwrap_or(1.0),
                offset: b.scalar("offset", &DOUBLE)?.unwrap_or(0.0),
            })
        }
    };
    let display_units = e
        .children_named("DisplayUnit")
        .map(|d| {
            Ok(DisplayUnit {
                name: d.required("name")?.to_string(),
                factor: d.scalar("factor", &DOUBLE)?.unwrap_or(1.0),
                offset: d.scalar("offset", &DOUBLE)?.unwrap_or(0.0),
            })
        })
        .collect::<Result<_, Error>>()?;
    Ok(Unit { name: e.required("name")?.to_string(), base_unit, display_units })
}

/// The one type element (`Real`, `Integer`, ...) of a variable or simple type.
fn type_element<'a>(e: &'a Element, what: &str) -> Result<&'a Element, Error> {
    let mut found = e.children.iter().filter(|c| TYPE_ELEMENTS.contains(&c.name.as_str()));
    let first = found
        .next()
        .ok_or_else(|| e.error(format!("{what} has no type element (one of Real, Integer, Boolean, String, Enumeration)")))?;
    if let Some(second) = found.next() {
        return Err(second.error(format!("{what} has a second type element (<{}> and <{}>)", first.name, second.name)));
    }
    Ok(first)
}

fn simple_type(e: &Element) -> Result<SimpleType, Error> {
    let t = type_element(e, "the simple type")?;
    let kind = match t.name.as_str() {
        "Real" => SimpleTypeKind::Real(RealAttributes::read(t)?),
        "Integer" => SimpleTypeKind::Integer(IntegerAttributes::read(t)?),
        "Boolean" => SimpleTypeKind::Boolean,
        "String" => SimpleTypeKind::String,
        _ => SimpleTypeKind::Enumeration(EnumerationType {
            quantity: t.string("quantity"),
            items: t
                .children_named("Item")
                .map(|i| {
                    Ok(Item {
                        name: i.required("name")?.to_string(),
                        value: i.required_scalar("value", &INT)?,
                        description: i.string("description"),
                    })
                })
                .collect::<Result<_, Error>>()?,
        }),
    };
    Ok(SimpleType { name: e.required("name")?.to_string(), description: e.string("description"), kind })
}

fn scalar_variable(e: &Element) -> Result<ScalarVariable, Error> {
    let name = e.required("name")?.to_string();
    let value_reference = e.required_scalar("valueReference", &UINT)?;
    let t = type_element(e, "the variable")?;
    let kind = match t.name.as_str() {
        "Real" => VariableKind::Real(RealVariable {
            declared_type: t.string("declaredType"),
            attributes: RealAttributes::read(t)?,
            start: t.scalar("start", &DOUBLE)?,
            derivative: t.scalar("derivative", &UINT)?,
            reinit: t.scalar("reinit", &BOOL)?,
        }),
        "Integer" => VariableKind::Integer(IntegerVariable {
            declared_type: t.string("declaredType"),
            attributes: IntegerAttributes::read(t)?,
            start: t.scalar("start", &INT)?,
        }),
        "Boolean" => VariableKind::Boolean(BooleanVariable {
            declared_type: t.string("declaredType"),
            start: t.scalar("start", &BOOL)?,
        }),
        "String" => VariableKind::String(StringVariable { declared_type: t.string("declaredType"), start: t.string("start") }),
        _ => VariableKind::Enumeration(EnumerationVariable {
            declared_type: t.required("declaredType")?.to_string(),
            attributes: IntegerAttributes::read(t)?,
            start: t.scalar("start", &INT)?,
        }),
    };
    Ok(ScalarVariable {
        name,
        value_reference,
        description: e.string("description"),
        causality: e.enumeration("causality", Causality::from_xml, CAUSALITIES)?.unwrap_or_default(),
        variability: e.enumeration("variability", Variability::from_xml, VARIABILITIES)?.unwrap_or_default(),
        initial: e.enumeration("initial", Initial::from_xml, INITIALS)?,
        can_handle_multiple_set_per_time_instant: e.scalar("canHandleMultipleSetPerTimeInstant", &BOOL)?,
        kind,
    })
}

/// An `<Unknown>` of a list; `n` variables.
fn unknown(e: &Element, n: usize) -> Result<Unknown, Error> {
    let in_range = |i: u32| i >= 1 && i as usize <= n;
    let index = e.required_scalar("index", &UINT)?;
    if !in_range(index) {
        return Err(e.invalid("index", &index.to_string(), format!("a variable index in 1..={n}")));
    }
    let dependencies = e.list("dependencies", |t| t.parse::<u32>().ok(), "unsigned integers")?;
    if let Some(bad) = dependencies.iter().flatten().find(|&&d| !in_range(d)) {
        return Err(e.invalid("dependencies", e.attr("dependencies").unwrap_or(""), format!("a list of variable indices in 1..={n} ({bad} is outside)")));
    }
    let dependencies_kind = e.list("dependenciesKind", DependencyKind::from_xml, "dependent, constant, fixed, tunable, discrete")?;
    match (&dependencies, &dependencies_kind) {
        (None, Some(_)) => return Err(e.error("dependenciesKind without dependencies")),
        (Some(d), Some(k)) if d.len() != k.len() => {
            return Err(e.error(format!("{} dependencies but {} dependenciesKind", d.len(), k.len())));
        }
        _ => {}
    }
    Ok(Unknown { index, dependencies, dependencies_kind })
}
