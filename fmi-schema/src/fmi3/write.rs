//! Writing an FMI 3.0 model description as XML text.

use super::*;
use crate::common::{join, write_dependencies, write_header, write_list, write_log_categories_and_experiment, write_units};
use crate::xml::{fmt_bool, fmt_double, Tag, Writer};

/// The XML text of `md`: elements in the order of the schema, optional
/// attributes only when present, each tag on its own line, reals in the
/// shortest form that reads back to the same value. [`read`] of the result
/// equals `md` (for a description [`read`] accepts).
pub fn write(md: &ModelDescription) -> String {
    let mut w = Writer::new();
    w.start(write_header(&md.fmi_version, &md.model_name, "instantiationToken", &md.instantiation_token, &md.about));
    if let Some(me) = &md.model_exchange {
        w.empty(me.write_attributes(Tag::new("ModelExchange")));
    }
    if let Some(cs) = &md.co_simulation {
        w.empty(cs.write_attributes(Tag::new("CoSimulation")));
    }
    write_units(&mut w, &md.unit_definitions);
    write_list(&mut w, "TypeDefinitions", &md.type_definitions, write_type_definition);
    write_log_categories_and_experiment(&mut w, &md.log_categories, md.default_experiment.as_ref());
    w.start(Tag::new("ModelVariables"));
    for v in &md.model_variables {
        write_variable(&mut w, v);
    }
    w.end("ModelVariables");
    let s = &md.model_structure;
    if s.outputs.is_empty() && s.continuous_state_derivatives.is_empty() && s.initial_unknowns.is_empty() && s.event_indicators.is_empty() {
        w.empty(Tag::new("ModelStructure"));
    } else {
        w.start(Tag::new("ModelStructure"));
        for (name, list) in [("Output", &s.outputs), ("ContinuousStateDerivative", &s.continuous_state_derivatives), ("InitialUnknown", &s.initial_unknowns), ("EventIndicator", &s.event_indicators)] {
            for u in list {
                w.empty(write_dependencies(Tag::new(name).attr("valueReference", &u.value_reference.to_string()), &u.dependencies, &u.dependencies_kind));
            }
        }
        w.end("ModelStructure");
    }
    w.end("fmiModelDescription");
    w.finish()
}

fn binary_attributes(tag: Tag, a: &BinaryAttributes) -> Tag {
    tag.opt("mimeType", a.mime_type.as_deref()).show("maxSize", a.max_size)
}

fn write_type_definition(w: &mut Writer, t: &TypeDefinition) {
    let element = format!("{}Type", t.var_type.as_str());
    let tag = Tag::new(&element).attr("name", &t.name).opt("description", t.description.as_deref());
    match &t.kind {
        TypeDefinitionKind::Float(r) => w.empty(r.write(tag)),
        TypeDefinitionKind::Integer(i) => w.empty(i.write(tag)),
        TypeDefinitionKind::Plain => w.empty(tag),
        TypeDefinitionKind::Binary(b) => w.empty(binary_attributes(tag, b)),
        TypeDefinitionKind::Enumeration(e) => e.write(w, tag, &element),
    }
}

fn write_variable(w: &mut Writer, v: &Variable) {
    let element = v.var_type.as_str();
    let mut tag = Tag::new(element)
        .attr("name", &v.name)
        .attr("valueReference", &v.value_reference.to_string())
        .opt("description", v.description.as_deref())
        .attr("causality", v.causality.as_str())
        .attr("variability", v.variability.as_str())
        .show("canHandleMultipleSetPerTimeInstant", v.can_handle_multiple_set_per_time_instant)
        .opt("clocks", v.clocks.as_ref().map(|c| join(c, u32::to_string)).as_deref())
        .opt("declaredType", v.declared_type.as_deref())
        .show("intermediateUpdate", v.intermediate_update)
        .show("previous", v.previous)
        .opt("initial", v.initial.map(|i| i.as_str()));
    let mut starts: &[String] = &[];
    match &v.kind {
        VariableKind::Float(f) => {
            tag = f
                .attributes
                .write(tag)
                .opt("start", f.start.as_ref().map(|s| join(s, |x| fmt_double(*x))).as_deref())
                .show("derivative", f.derivative)
                .show("reinit", f.reinit);
        }
        VariableKind::Integer(i) | VariableKind::Enumeration(i) => {
            tag = i.attributes.write(tag).opt("start", i.start.as_ref().map(|s| join(s, i128::to_string)).as_deref());
        }
        VariableKind::Boolean(b) => tag = tag.opt("start", b.as_ref().map(|s| join(s, |x| fmt_bool(*x).to_string())).as_deref()),
        VariableKind::String(s) => starts = s,
        VariableKind::Binary(s, b) => {
            tag = binary_attributes(tag, b);
            starts = s;
        }
        VariableKind::Clock => {}
    }
    if v.dimensions.is_empty() && starts.is_empty() {
        w.empty(tag);
        return;
    }
    w.start(tag);
    for d in &v.dimensions {
        w.empty(Tag::new("Dimension").show("start", d.start).show("valueReference", d.value_reference));
    }
    for s in starts {
        w.empty(Tag::new("Start").attr("value", s));
    }
    w.end(element);
}
