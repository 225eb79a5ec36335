//! Writing an FMI 2.0 model description as XML text.

use super::*;
use crate::common::{write_dependencies, write_header, write_list, write_log_categories_and_experiment, write_units, write_with_source_files};
use crate::xml::{Tag, Writer};

/// The XML text of `md`: elements and attributes in the order of the schema,
/// optional attributes only when present, each tag on its own line (two
/// spaces of indent per level), reals in the shortest form that reads back
/// to the same value. [`read`] of the result equals `md`.
pub fn write(md: &ModelDescription) -> String {
    let mut w = Writer::new();
    w.start(write_header(&md.fmi_version, &md.model_name, "guid", &md.guid, &md.about).show("numberOfEventIndicators", md.number_of_event_indicators));
    if let Some(me) = &md.model_exchange {
        write_with_source_files(&mut w, "ModelExchange", me.write_attributes(Tag::new("ModelExchange")), &me.source_files);
    }
    if let Some(cs) = &md.co_simulation {
        write_with_source_files(&mut w, "CoSimulation", cs.write_attributes(Tag::new("CoSimulation")), &cs.source_files);
    }
    write_units(&mut w, &md.unit_definitions);
    write_list(&mut w, "TypeDefinitions", &md.type_definitions, write_simple_type);
    write_log_categories_and_experiment(&mut w, &md.log_categories, md.default_experiment.as_ref());
    w.start(Tag::new("ModelVariables"));
    for v in &md.model_variables {
        write_variable(&mut w, v);
    }
    w.end("ModelVariables");
    w.start(Tag::new("ModelStructure"));
    for (name, list) in [
        ("Outputs", &md.model_structure.outputs),
        ("Derivatives", &md.model_structure.derivatives),
        ("InitialUnknowns", &md.model_structure.initial_unknowns),
    ] {
        write_list(&mut w, name, list, |w, u| {
            w.empty(write_dependencies(Tag::new("Unknown").attr("index", &u.index.to_string()), &u.dependencies, &u.dependencies_kind))
        });
    }
    w.end("ModelStructure");
    w.end("fmiModelDescription");
    w.finish()
}

fn write_simple_type(w: &mut Writer, t: &SimpleType) {
    w.start(Tag::new("SimpleType").attr("name", &t.name).opt("description", t.description.as_deref()));
    match &t.kind {
        SimpleTypeKind::Real(r) => w.empty(r.write(Tag::new("Real"))),
        SimpleTypeKind::Integer(i) => w.empty(i.write(Tag::new("Integer"))),
        SimpleTypeKind::Boolean => w.empty(Tag::new("Boolean")),
        SimpleTypeKind::String => w.empty(Tag::new("String")),
        SimpleTypeKind::Enumeration(e) => e.write(w, Tag::new("Enumeration"), "Enumeration"),
    }
    w.end("SimpleType");
}

fn write_variable(w: &mut Writer, v: &ScalarVariable) {
    w.start(
        Tag::new("ScalarVariable")
            .attr("name", &v.name)
            .attr("valueReference", &v.value_reference.to_string())
            .opt("description", v.description.as_deref())
            .attr("causality", v.causality.as_str())
            .attr("variability", v.variability.as_str())
            .opt("initial", v.initial.map(|i| i.as_str()))
            .show("canHandleMultipleSetPerTimeInstant", v.can_handle_multiple_set_per_time_instant),
    );
    let tag = match &v.kind {
        VariableKind::Real(r) => r
            .attributes
            .write(Tag::new("Real").opt("declaredType", r.declared_type.as_deref()))
            .double("start", r.start)
            .show("derivative", r.derivative)
            .show("reinit", r.reinit),
        VariableKind::Integer(i) => {
            i.attributes.write(Tag::new("Integer").opt("declaredType", i.declared_type.as_deref())).show("start", i.start)
        }
        VariableKind::Boolean(b) => {
            Tag::new("Boolean").opt("declaredType", b.declared_type.as_deref()).show("start", b.start)
        }
        VariableKind::String(s) => {
            Tag::new("String").opt("declaredType", s.declared_type.as_deref()).opt("start", s.start.as_deref())
        }
        VariableKind::Enumeration(e) => {
            e.attributes.write(Tag::new("Enumeration").attr("declaredType", &e.declared_type)).show("start", e.start)
        }
    };
    w.empty(tag);
    w.end("ScalarVariable");
}
