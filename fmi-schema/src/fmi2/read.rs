//! Reading an FMI 2.0 model description from its XML text.

use super::*;
use crate::common::{read_dependencies, read_header, read_log_categories_and_experiment, read_root, read_source_files, read_units};
use crate::xml::{Element, BOOL, DOUBLE, INT, UINT};
use crate::Error;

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
    let (root, fmi_version) = read_root(xml, "2.", FMI_VERSION)?;
    let mut md = ModelDescription { fmi_version, ..ModelDescription::default() };
    (md.model_name, md.guid, md.about) = read_header(&root, "guid")?;
    md.number_of_event_indicators = root.scalar("numberOfEventIndicators", &UINT)?;
    if let Some(e) = root.child("ModelExchange")? {
        let attributes = ModelExchange::read_attributes(e)?;
        md.model_exchange = Some(ModelExchange { source_files: read_source_files(e)?, ..attributes });
    }
    if let Some(e) = root.child("CoSimulation")? {
        let attributes = CoSimulation::read_attributes(e)?;
        md.co_simulation = Some(CoSimulation { source_files: read_source_files(e)?, ..attributes });
    }
    md.unit_definitions = read_units(&root)?;
    if let Some(e) = root.child("TypeDefinitions")? {
        md.type_definitions = e.children_named("SimpleType").map(simple_type).collect::<Result<_, _>>()?;
    }
    (md.log_categories, md.default_experiment) = read_log_categories_and_experiment(&root)?;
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

/// The one type element (`Real`, `Integer`, ...) of a variable or simple type.
fn type_element<'a>(e: &'a Element, what: &str) -> Result<&'a Element, Error> {
    let mut found = e.children.iter().filter(|c| VarType::from_xml(&c.name).is_some());
    let first = found
        .next()
        .ok_or_else(|| e.error(format!("{what} has no type element (one of {})", VarType::values())))?;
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
        _ => SimpleTypeKind::Enumeration(EnumerationType::read(t, &INT)?),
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
        causality: e.enumeration("causality", Causality::from_xml, &Causality::values())?.unwrap_or_default(),
        variability: e.enumeration("variability", Variability::from_xml, &Variability::values())?.unwrap_or_default(),
        initial: e.enumeration("initial", Initial::from_xml, &Initial::values())?,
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
    let (dependencies, dependencies_kind) = read_dependencies(e, "unsigned integers", |d| {
        if in_range(d) {
            Ok(())
        } else {
            Err(format!("a list of variable indices in 1..={n} ({d} is outside)"))
        }
    })?;
    Ok(Unknown { index, dependencies, dependencies_kind })
}
