//! Reading an FMI 3.0 model description from its XML text.

use super::*;
use crate::common::{read_dependencies, read_header, read_log_categories_and_experiment, read_root, read_units};
use crate::xml::{Element, Scalar, BOOL, DOUBLE, UINT};
use crate::Error;
use std::collections::HashSet;

/// `xs:unsignedLong`.
const ULONG: Scalar<u64> = Scalar { what: "an unsigned integer (xs:unsignedLong)", parse: |s| s.trim().parse().ok() };
/// `xs:long`.
const LONG: Scalar<i64> = Scalar { what: "an integer (xs:long)", parse: |s| s.trim().parse().ok() };

/// Read an FMI 3.0 `modelDescription.xml`.
///
/// Refused, with an [`Error`] naming the line, element and attribute:
/// malformed XML; another root element; an `fmiVersion` other than 3.x; a
/// missing required attribute; a value that is not of its XML Schema type or
/// not one of its enumeration values; an integer `start`, `min` or `max`
/// outside its type's range (e.g. 300 for a `UInt8`); an enumeration without
/// `declaredType`; a `declaredType` that names no type definition, or one of
/// another type; two variables with the same value reference; not exactly
/// one independent variable; `<ModelStructure>` value references that name no
/// variable, or outputs that are not outputs; a `dependenciesKind` list whose
/// length differs from `dependencies`.
pub fn read(xml: &str) -> Result<ModelDescription, Error> {
    let (root, fmi_version) = read_root(xml, "3.", FMI_VERSION)?;
    let mut md = ModelDescription { fmi_version, ..ModelDescription::default() };
    (md.model_name, md.instantiation_token, md.about) = read_header(&root, "instantiationToken")?;
    if let Some(e) = root.child("CoSimulation")? {
        md.co_simulation = Some(CoSimulation::read_attributes(e)?);
    }
    if let Some(e) = root.child("ModelExchange")? {
        md.model_exchange = Some(ModelExchange::read_attributes(e)?);
    }
    md.unit_definitions = read_units(&root)?;
    if let Some(e) = root.child("TypeDefinitions")? {
        md.type_definitions = e.children.iter().map(type_definition).collect::<Result<_, _>>()?;
    }
    (md.log_categories, md.default_experiment) = read_log_categories_and_experiment(&root)?;
    let vars = root.child("ModelVariables")?.ok_or_else(|| root.error("no <ModelVariables>"))?;
    let mut seen = HashSet::new();
    for e in &vars.children {
        let v = variable(e, &md.type_definitions)?;
        if !seen.insert(v.value_reference) {
            let first = md.by_value_reference(v.value_reference).map_or("", |f| f.name.as_str());
            return Err(e.error(format!("valueReference {} is also that of \"{first}\"", v.value_reference)));
        }
        md.model_variables.push(v);
    }
    let independent = md.model_variables.iter().filter(|v| v.causality == Causality::Independent).count();
    if independent != 1 {
        return Err(vars.error(format!("{independent} variables have causality=\"independent\"; FMI 3.0 requires exactly one")));
    }
    if let Some(e) = root.child("ModelStructure")? {
        let list = |name: &str| -> Result<Vec<Unknown>, Error> { e.children_named(name).map(|u| unknown(u, &seen)).collect() };
        md.model_structure = ModelStructure {
            outputs: list("Output")?,
            continuous_state_derivatives: list("ContinuousStateDerivative")?,
            initial_unknowns: list("InitialUnknown")?,
            event_indicators: list("EventIndicator")?,
        };
        for (u, el) in md.model_structure.outputs.iter().zip(e.children_named("Output")) {
            let v = md.by_value_reference(u.value_reference).map(|v| (v.name.as_str(), v.causality));
            if let Some((name, c)) = v.filter(|(_, c)| *c != Causality::Output) {
                return Err(el.error(format!("valueReference {} is \"{name}\", a {c}, not an output", u.value_reference)));
            }
        }
    }
    Ok(md)
}

/// An integer attribute of type `ty`, checked against the type's range.
fn integer(e: &Element, name: &'static str, ty: VarType) -> Result<Option<i128>, Error> {
    let Some(text) = e.attr(name) else { return Ok(None) };
    let (lo, hi) = ty.integer_range().unwrap_or((i64::MIN.into(), i64::MAX.into()));
    match text.trim().parse::<i128>() {
        Ok(x) if (lo..=hi).contains(&x) => Ok(Some(x)),
        _ => Err(e.invalid(name, text, format!("an integer of type {ty} ({lo}..={hi})"))),
    }
}

/// A `start` list of integers of type `ty`.
fn integer_start(e: &Element, ty: VarType) -> Result<Option<Vec<i128>>, Error> {
    let (lo, hi) = ty.integer_range().unwrap_or((i64::MIN.into(), i64::MAX.into()));
    e.list("start", |t| t.parse::<i128>().ok().filter(|x| (lo..=hi).contains(x)), &format!("integers of type {ty} ({lo}..={hi})"))
}

fn integer_attributes(e: &Element, ty: VarType) -> Result<IntegerAttributes, Error> {
    IntegerAttributes::read_with(e, |name| integer(e, name, ty))
}

fn binary_attributes(e: &Element) -> Result<BinaryAttributes, Error> {
    Ok(BinaryAttributes { mime_type: e.string("mimeType"), max_size: e.scalar("maxSize", &ULONG)? })
}

fn type_definition(e: &Element) -> Result<TypeDefinition, Error> {
    let var_type = e
        .name
        .strip_suffix("Type")
        .and_then(VarType::from_element)
        .ok_or_else(|| e.error(format!("<{}> is not a type definition (Float64Type, Int32Type, ..., EnumerationType, ClockType)", e.name)))?;
    let kind = match var_type {
        VarType::Float32 | VarType::Float64 => TypeDefinitionKind::Float(RealAttributes::read(e)?),
        VarType::Boolean | VarType::String | VarType::Clock => TypeDefinitionKind::Plain,
        VarType::Binary => TypeDefinitionKind::Binary(binary_attributes(e)?),
        VarType::Enumeration => TypeDefinitionKind::Enumeration(EnumerationType::read(e, &LONG)?),
        _ => TypeDefinitionKind::Integer(integer_attributes(e, var_type)?),
    };
    Ok(TypeDefinition { name: e.required("name")?.to_string(), description: e.string("description"), var_type, kind })
}

/// The `value`s of the `<Start>` children of a `String` or `Binary` variable.
fn start_children(e: &Element, hex: bool) -> Result<Vec<String>, Error> {
    e.children_named("Start")
        .map(|s| {
            let v = s.attr("value").unwrap_or("");
            if hex && (v.len() % 2 != 0 || !v.bytes().all(|b| b.is_ascii_hexdigit())) {
                return Err(s.invalid("value", v, "hexadecimal bytes (xs:hexBinary)"));
            }
            Ok(v.to_string())
        })
        .collect()
}

fn variable(e: &Element, types: &[TypeDefinition]) -> Result<Variable, Error> {
    let var_type = VarType::from_element(&e.name)
        .ok_or_else(|| e.error(format!("<{}> is not a variable element (Float32, Float64, Int8, ..., Enumeration, Clock)", e.name)))?;
    let name = e.required("name")?.to_string();
    let value_reference = e.required_scalar("valueReference", &UINT)?;
    let declared_type = e.string("declaredType");
    if let Some(t) = &declared_type {
        match types.iter().find(|d| &d.name == t) {
            None => return Err(e.invalid("declaredType", t, "the name of a type definition")),
            Some(d) if d.var_type != var_type => {
                return Err(e.invalid("declaredType", t, format!("a {var_type} type definition (it is a {}Type)", d.var_type)));
            }
            Some(_) => {}
        }
    }
    let kind = match var_type {
        VarType::Float32 | VarType::Float64 => VariableKind::Float(FloatVariable {
            attributes: RealAttributes::read(e)?,
            start: e.list("start", DOUBLE.parse, "numbers (xs:double)")?,
            derivative: e.scalar("derivative", &UINT)?,
            reinit: e.scalar("reinit", &BOOL)?,
        }),
        VarType::Boolean => VariableKind::Boolean(e.list("start", BOOL.parse, "booleans (true, false, 1 or 0)")?),
        VarType::String => VariableKind::String(start_children(e, false)?),
        VarType::Binary => VariableKind::Binary(start_children(e, true)?, binary_attributes(e)?),
        VarType::Clock => VariableKind::Clock,
        VarType::Enumeration => {
            if declared_type.is_none() {
                return Err(Error::MissingAttribute { element: e.path.clone(), attribute: "declaredType", line: e.line });
            }
            VariableKind::Enumeration(IntegerVariable { attributes: integer_attributes(e, var_type)?, start: integer_start(e, var_type)? })
        }
        _ => VariableKind::Integer(IntegerVariable { attributes: integer_attributes(e, var_type)?, start: integer_start(e, var_type)? }),
    };
    let causality = e.enumeration("causality", Causality::from_xml, &Causality::values())?.unwrap_or_default();
    let variability = match e.enumeration("variability", Variability::from_xml, &Variability::values())? {
        Some(v) => v,
        None if matches!(causality, Causality::Parameter | Causality::CalculatedParameter | Causality::StructuralParameter) => Variability::Fixed,
        None if var_type.is_float() => Variability::Continuous,
        None => Variability::Discrete,
    };
    let dimensions = e
        .children_named("Dimension")
        .map(|d| Ok(Dimension { start: d.scalar("start", &ULONG)?, value_reference: d.scalar("valueReference", &UINT)? }))
        .collect::<Result<_, Error>>()?;
    Ok(Variable {
        name,
        value_reference,
        description: e.string("description"),
        causality,
        variability,
        initial: e.enumeration("initial", Initial::from_xml, &Initial::values())?,
        can_handle_multiple_set_per_time_instant: e.scalar("canHandleMultipleSetPerTimeInstant", &BOOL)?,
        intermediate_update: e.scalar("intermediateUpdate", &BOOL)?,
        previous: e.scalar("previous", &UINT)?,
        declared_type,
        clocks: e.list("clocks", |t| t.parse::<u32>().ok(), "value references")?,
        dimensions,
        var_type,
        kind,
    })
}

/// An unknown of `<ModelStructure>`; `known` holds every value reference of the file.
fn unknown(e: &Element, known: &HashSet<u32>) -> Result<Unknown, Error> {
    let value_reference = e.required_scalar("valueReference", &UINT)?;
    if !known.contains(&value_reference) {
        return Err(e.invalid("valueReference", &value_reference.to_string(), "the value reference of a variable"));
    }
    let (dependencies, dependencies_kind) = read_dependencies(e, "value references", |d| {
        if known.contains(&d) {
            Ok(())
        } else {
            Err(format!("a list of value references of variables ({d} is none)"))
        }
    })?;
    Ok(Unknown { value_reference, dependencies, dependencies_kind })
}
