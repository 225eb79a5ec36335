//! Writing an FMI 2.0 model description as XML text.

use super::*;
use crate::xml::{Tag, Writer};

/// The XML text of `md`: elements and attributes in the order of the schema,
/// optional attributes only when present, each tag on its own line (two
/// spaces of indent per level), reals in the shortest form that reads back
/// to the same value. [`read`] of the result equals `md`.
pub fn write(md: &ModelDescription) -> String {
    let mut w = Writer::new();
    w.start(
        Tag::new("fmiModelDescription")
            .attr("fmiVersion", &md.fmi_version)
            .attr("modelName", &md.model_name)
            .attr("guid", &md.guid)
            .opt("description", md.description.as_deref())
            .opt("author", md.author.as_deref())
            .opt("version", md.version.as_deref())
            .opt("copyright", md.copyright.as_deref())
            .opt("license", md.license.as_deref())
            .opt("generationTool", md.generation_tool.as_deref())
            .opt("generationDateAndTime", md.generation_date_and_time.as_deref())
            .opt("variableNamingConvention", md.variable_naming_convention.map(|v| v.as_str()))
            .show("numberOfEventIndicators", md.number_of_event_indicators),
    );
    if let Some(me) = &md.model_exchange {
        let tag = Tag::new("ModelExchange")
            .attr("modelIdentifier", &me.model_identifier)
            .flag("needsExecutionTool", me.needs_execution_tool)
            .flag("completedIntegratorStepNotNeeded", me.completed_integrator_step_not_needed)
            .flag("canBeInstantiatedOnlyOncePerProcess", me.can_be_instantiated_only_once_per_process)
            .flag("canNotUseMemoryManagementFunctions", me.can_not_use_memory_management_functions)
            .flag("canGetAndSetFMUstate", me.can_get_and_set_fmu_state)
            .flag("canSerializeFMUstate", me.can_serialize_fmu_state)
            .flag("providesDirectionalDerivative", me.provides_directional_derivative);
        with_source_files(&mut w, "ModelExchange", tag, &me.source_files);
    }
    if let Some(cs) = &md.co_simulation {
        let tag = Tag::new("CoSimulation")
            .attr("modelIdentifier", &cs.model_identifier)
            .flag("needsExecutionTool", cs.needs_execution_tool)
            .flag("canHandleVariableCommunicationStepSize", cs.can_handle_variable_communication_step_size)
            .flag("canInterpolateInputs", cs.can_interpolate_inputs)
            .attr("maxOutputDerivativeOrder", &cs.max_output_derivative_order.to_string())
            .flag("canRunAsynchronuously", cs.can_run_asynchronuously)
            .flag("canBeInstantiatedOnlyOncePerProcess", cs.can_be_instantiated_only_once_per_process)
            .flag("canNotUseMemoryManagementFunctions", cs.can_not_use_memory_management_functions)
            .flag("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state)
            .flag("canSerializeFMUstate", cs.can_serialize_fmu_state)
            .flag("providesDirectionalDerivative", cs.provides_directional_derivative);
        with_source_files(&mut w, "CoSimulation", tag, &cs.source_files);
    }
    write_units(&mut w, &md.unit_definitions);
    if !md.type_definitions.is_empty() {
        w.start(Tag::new("TypeDefinitions"));
        for t in &md.type_definitions {
            write_simple_type(&mut w, t);
        }
        w.end("TypeDefinitions");
    }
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
        if list.is_empty() {
            continue;
        }
        w.start(Tag::new(name));
        for u in list {
            let join = |v: &[String]| v.join(" ");
            let deps = u.dependencies.as_ref().map(|d| join(&d.iter().map(u32::to_string).collect::<Vec<_>>()));
            let kinds = u.dependencies_kind.as_ref().map(|k| join(&k.iter().map(|x| x.as_str().to_string()).collect::<Vec<_>>()));
            w.empty(
                Tag::new("Unknown")
                    .attr("index", &u.index.to_string())
                    .opt("dependencies", deps.as_deref())
                    .opt("dependenciesKind", kinds.as_deref()),
            );
        }
        w.end(name);
    }
    w.end("ModelStructure");
    w.end("fmiModelDescription");
    w.finish()
}

/// `<UnitDefinitions>` when there are units (the same element in FMI 3.0).
pub(crate) fn write_units(w: &mut Writer, units: &[Unit]) {
    if !units.is_empty() {
        w.start(Tag::new("UnitDefinitions"));
        for u in units {
            write_unit(w, u);
        }
        w.end("UnitDefinitions");
    }
}

/// `<LogCategories>` and `<DefaultExperiment>`, each when present (the same elements in FMI 3.0).
pub(crate) fn write_log_categories_and_experiment(w: &mut Writer, categories: &[Category], experiment: Option<&DefaultExperiment>) {
    if !categories.is_empty() {
        w.start(Tag::new("LogCategories"));
        for c in categories {
            w.empty(Tag::new("Category").attr("name", &c.name).opt("description", c.description.as_deref()));
        }
        w.end("LogCategories");
    }
    if let Some(d) = experiment {
        w.empty(
            Tag::new("DefaultExperiment")
                .double("startTime", d.start_time)
                .double("stopTime", d.stop_time)
                .double("tolerance", d.tolerance)
                .double("stepSize", d.step_size),
        );
    }
}

fn with_source_files(w: &mut Writer, name: &str, tag: Tag, files: &[String]) {
    if files.is_empty() {
        w.empty(tag);
        return;
    }
    w.start(tag);
    w.start(Tag::new("SourceFiles"));
    for f in files {
        w.empty(Tag::new("File").attr("name", f));
    }
    w.end("SourceFiles");
    w.end(name);
}

/// A `<Unit>` (the same element in FMI 3.0).
pub(crate) fn write_unit(w: &mut Writer, u: &Unit) {
    let tag = Tag::new("Unit").attr("name", &u.name);
    if u.base_unit.is_none() && u.display_units.is_empty() {
        w.empty(tag);
        return;
    }
    w.start(tag);
    if let Some(b) = &u.base_unit {
        let mut t = Tag::new("BaseUnit");
        for (name, x) in ["kg", "m", "s", "A", "K", "mol", "cd", "rad"].into_iter().zip(b.exponents()) {
            t = t.show(name, (x != 0).then_some(x));
        }
        t = t.double("factor", (b.factor != 1.0).then_some(b.factor));
        t = t.double("offset", (b.offset != 0.0).then_some(b.offset));
        w.empty(t);
    }
    for d in &u.display_units {
        w.empty(
            Tag::new("DisplayUnit")
                .attr("name", &d.name)
                .double("factor", (d.factor != 1.0).then_some(d.factor))
                .double("offset", (d.offset != 0.0).then_some(d.offset)),
        );
    }
    w.end("Unit");
}

fn write_simple_type(w: &mut Writer, t: &SimpleType) {
    w.start(Tag::new("SimpleType").attr("name", &t.name).opt("description", t.description.as_deref()));
    match &t.kind {
        SimpleTypeKind::Real(r) => w.empty(r.write(Tag::new("Real"))),
        SimpleTypeKind::Integer(i) => w.empty(i.write(Tag::new("Integer"))),
        SimpleTypeKind::Boolean => w.empty(Tag::new("Boolean")),
        SimpleTypeKind::String => w.empty(Tag::new("String")),
        SimpleTypeKind::Enumeration(e) => {
            let tag = Tag::new("Enumeration").opt("quantity", e.quantity.as_deref());
            if e.items.is_empty() {
                w.empty(tag);
            } else {
                w.start(tag);
                for i in &e.items {
                    w.empty(
                        Tag::new("Item")
                            .attr("name", &i.name)
                            .attr("value", &i.value.to_string())
                            .opt("description", i.description.as_deref()),
                    );
                }
                w.end("Enumeration");
            }
        }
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
