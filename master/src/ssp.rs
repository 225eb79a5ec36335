//! SSP 1.0 (System Structure and Parameterization, Modelica Association):
//! the system file other tools read. [`export`] writes a scenario as an
//! `.ssp` archive (`SystemStructure.ssd`, the FMUs and the parameter values
//! as `.ssv` files under `resources/`, the default experiment, and our
//! algorithm settings as an annotation in our own namespace); [`load`] reads
//! an `.ssp` archive, an `.ssd` file or a folder holding one into a
//! [`Scenario`], flattening nested systems through their connectors.
//!
//! Parameter values beyond SSP 1.0's types: a 64-bit integer that does not fit
//! `ssv:Integer` (`xs:int`) is written as an `ssv:String` of its decimal
//! digits and read back exactly (`wide_integer`); a `Binary` is an
//! `ssv:Binary` (hex).
//!
//! What SSP has and we do not (signal dictionaries, parameter mappings,
//! connection transformations, components that are not FMI co-simulation
//! FMUs) is refused by name, never ignored.
//!
//! Architecture invariant: data translation only. A loaded SSP is made
//! through the [`Scenario::builder`] (its settings tables and unit options
//! through the TOML reader's functions), so every rule of a scenario applies
//! to it unchanged, with messages naming the SSD element or `.ssv` parameter;
//! an export writes the scenario in memory, never rereads its file.

use crate::fmi::md::VarType;
use crate::fmi::md::Causality;
use crate::scenario::{ConnectionKeys, Origin, Scenario, ScenarioBuilder, ScenarioError, Setting, Source, UnitDecl, SETTINGS_TABLES};
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;

const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// Our annotation: the scenario's `[simulation]`, `[algorithm]`, `[output]`,
/// `[engine]` and `[[coupling]]` tables as TOML text.
pub const ANNOTATION_TYPE: &str = "org.cosim.scenario";
const NS_COSIM: &str = "urn:cosim:ssp:scenario:1";
/// Our annotation on a component: the `[[unit]]` options SSP has no element
/// for (`stop_time_defined`, `isolate`, `timeout_s`, `kind`, `solver`, `rtol`,
/// `atol`), as attributes of `cosim:Unit`.
pub const UNIT_ANNOTATION_TYPE: &str = "org.cosim.unit";
const NS_COSIM_UNIT: &str = "urn:cosim:ssp:unit:1";
/// The only component type we run.
const FMU_TYPE: &str = "application/x-fmu-sharedlibrary";

/// Whether `path` names an SSP system: an `.ssp` archive, an `.ssd` file, or a folder with `SystemStructure.ssd`.
pub fn is_ssp(path: &Path) -> bool {
    matches!(path.extension().and_then(|e| e.to_str()), Some("ssp" | "ssd")) || path.join("SystemStructure.ssd").is_file()
}

fn xml_escape(s: &str) -> String {
    quick_xml::escape::escape(s).into_owned()
}

/// Write `scenario` (as it is in memory, settings set in code included) as an SSP
/// 1.0 archive at `out`. A String parameter naming a file relative to the
/// scenario is bound to the file's bare name, and the file is packed into the
/// `resources/` folder of the unit's FMU (a copy of the FMU with it added), so
/// a unit that resolves relative files against its resources (ours do, see
/// fmu-export's `Ctx::resolve_path`) finds it wherever the archive is run.
/// The `[[unit]]` options SSP has no element for (`stop_time_defined`,
/// `isolate`, `timeout_s`, `kind`, `solver`, `rtol`, `atol`) go into a
/// component annotation ([`UNIT_ANNOTATION_TYPE`]), so nothing is lost.
pub fn export(scenario: &Scenario, out: &Path) -> Result<(), String> {
    let settings_toml = scenario.settings_tables().to_string();
    let base = scenario.dir.clone();

    // Resources: each distinct FMU once. A data file a String parameter names
    // (relative to the scenario) goes into the `resources/` folder of the FMU
    // that reads it, which finds it there through `fmuResourceLocation`
    // wherever the archive is run (the parameter is bound to the bare name);
    // an FMU with such files is packed as a copy with them added.
    let mut files: BTreeMap<String, Packed> = BTreeMap::new();
    let add_file = |files: &mut BTreeMap<String, Packed>, packed: Packed| -> String {
        let stem = packed.fmu.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "file".into());
        let mut name = format!("resources/{stem}");
        let mut k = 1;
        while files.get(&name).is_some_and(|p| *p != packed) {
            k += 1;
            name = format!("resources/{k}_{stem}");
        }
        files.insert(name.clone(), packed);
        name
    };

    let mut ssd = String::new();
    let name = scenario.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "system".into());
    let _ = writeln!(ssd, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(ssd, r#"<ssd:SystemStructureDescription xmlns:ssd="{NS_SSD}" xmlns:ssc="{NS_SSC}" xmlns:ssv="{NS_SSV}" version="1.0" name="{}" generationTool="cosim">"#, xml_escape(&name));
    let _ = writeln!(ssd, r#"  <ssd:System name="{}">"#, xml_escape(&name));
    let _ = writeln!(ssd, "    <ssd:Elements>");
    let mut ssv_files: Vec<(String, String)> = Vec::new();
    for u in &scenario.units {
        let (_, md) = crate::fmi::import::read_model_description(&u.fmu).map_err(|e| e.to_string())?;
        // The data files this unit's String parameters name, with their names in the FMU's resources/.
        let mut data: Vec<(String, PathBuf)> = Vec::new();
        let mut bound: HashMap<usize, String> = HashMap::new();
        for (k, st) in u.settings.iter().enumerate() {
            let toml::Value::String(text) = &st.value else { continue };
            let p = base.join(text);
            if text.is_empty() || !Path::new(text).is_relative() || !p.is_file() {
                continue;
            }
            let p = p.canonicalize().unwrap_or(p);
            let name = match data.iter().find(|(_, q)| *q == p) {
                Some((n, _)) => n.clone(),
                None => {
                    let taken = fmu_entries(&u.fmu)?;
                    let stem = p.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "file".into());
                    let mut name = stem.clone();
                    let mut j = 1;
                    while taken.contains(&format!("resources/{name}")) || data.iter().any(|(n, _)| *n == name) {
                        j += 1;
                        name = format!("{j}_{stem}");
                    }
                    data.push((name.clone(), p));
                    name
                }
            };
            bound.insert(k, name);
        }
        let fmu_path = u.fmu.canonicalize().unwrap_or(u.fmu.clone());
        let entry = add_file(&mut files, Packed { fmu: fmu_path, data });
        let _ = writeln!(ssd, r#"      <ssd:Component name="{}" type="{FMU_TYPE}" source="{}">"#, xml_escape(&u.name), xml_escape(&entry));
        let ports: Vec<_> = md.variables.iter().filter(|v| matches!(v.causality, Causality::Input | Causality::Output)).collect();
        if !ports.is_empty() {
            let _ = writeln!(ssd, "        <ssd:Connectors>");
            for v in ports {
                let kind = if v.causality == Causality::Input { "input" } else { "output" };
                let _ = writeln!(ssd, r#"          <ssd:Connector name="{}" kind="{kind}"><ssc:{}/></ssd:Connector>"#, xml_escape(&v.name), type_element(v.var_type));
            }
            let _ = writeln!(ssd, "        </ssd:Connectors>");
        }
        if !u.settings.is_empty() {
            let mut ssv = String::new();
            let _ = writeln!(ssv, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
            let _ = writeln!(ssv, r#"<ssv:ParameterSet xmlns:ssv="{NS_SSV}" xmlns:ssc="{NS_SSC}" version="1.0" name="{}">"#, xml_escape(&u.name));
            let _ = writeln!(ssv, "  <ssv:Parameters>");
            for (k, s) in u.settings.iter().enumerate() {
                let v = md.find(&s.variable).ok_or_else(|| format!("{}: unit `{}` has no variable `{}`", s.origin, u.name, s.variable))?;
                let value = match (&s.value, v.var_type) {
                    (toml::Value::Float(x), VarType::Real) => format!(r#"<ssv:Real value="{x:?}"/>"#),
                    (toml::Value::Integer(x), VarType::Real) => format!(r#"<ssv:Real value="{:?}"/>"#, *x as f64),
                    (toml::Value::Integer(x), VarType::Integer | VarType::Enumeration) => format!(r#"<ssv:Integer value="{x}"/>"#),
                    (toml::Value::Integer(_) | toml::Value::String(_), VarType::Int64 | VarType::UInt64) => wide_integer(&s.value),
                    (toml::Value::Boolean(b), VarType::Boolean) => format!(r#"<ssv:Boolean value="{b}"/>"#),
                    (toml::Value::String(text), VarType::Binary) => format!(r#"<ssv:Binary value="{}"/>"#, xml_escape(text.trim())),
                    (toml::Value::String(text), VarType::String) => {
                        let text = bound.get(&k).unwrap_or(text);
                        format!(r#"<ssv:String value="{}"/>"#, xml_escape(text))
                    }
                    (value, t) => return Err(format!("{}: `{}.{}` = {value} does not fit its type {t:?}", s.origin, u.name, s.variable)),
                };
                let _ = writeln!(ssv, r#"    <ssv:Parameter name="{}">{value}</ssv:Parameter>"#, xml_escape(&s.variable));
            }
            let _ = writeln!(ssv, "  </ssv:Parameters>");
            let _ = writeln!(ssv, "</ssv:ParameterSet>");
            let entry = format!("resources/{}.ssv", u.name);
            let _ = writeln!(ssd, r#"        <ssd:ParameterBindings><ssd:ParameterBinding source="{}"/></ssd:ParameterBindings>"#, xml_escape(&entry));
            ssv_files.push((entry, ssv));
        }
        let options = unit_option_attributes(u);
        if !options.is_empty() {
            // Our unit options, in our own namespace (SSP 1.0 has no element for them).
            let _ = writeln!(
                ssd,
                r#"        <ssd:Annotations><ssc:Annotation type="{UNIT_ANNOTATION_TYPE}"><cosim:Unit xmlns:cosim="{NS_COSIM_UNIT}"{options}/></ssc:Annotation></ssd:Annotations>"#
            );
        }
        let _ = writeln!(ssd, "      </ssd:Component>");
    }
    let _ = writeln!(ssd, "    </ssd:Elements>");
    if !scenario.connections.is_empty() {
        let _ = writeln!(ssd, "    <ssd:Connections>");
        for c in &scenario.connections {
            let _ = writeln!(
                ssd,
                r#"      <ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}"/>"#,
                xml_escape(&c.from.0),
                xml_escape(&c.from.1),
                xml_escape(&c.to.0),
                xml_escape(&c.to.1)
            );
        }
        let _ = writeln!(ssd, "    </ssd:Connections>");
    }
    let _ = writeln!(ssd, "  </ssd:System>");
    let stop = match &scenario.stop {
        crate::scenario::Stop::Time(t) => format!(r#" stopTime="{t:?}""#),
        crate::scenario::Stop::Cycles { .. } => String::new(),
    };
    let _ = writeln!(ssd, r#"  <ssd:DefaultExperiment startTime="{:?}"{stop}/>"#, scenario.start_time);
    let _ = writeln!(ssd, "  <ssd:Annotations>");
    let _ = writeln!(ssd, r#"    <ssc:Annotation type="{ANNOTATION_TYPE}"><cosim:Scenario xmlns:cosim="{NS_COSIM}">{}</cosim:Scenario></ssc:Annotation>"#, xml_escape(&settings_toml));
    let _ = writeln!(ssd, "  </ssd:Annotations>");
    let _ = writeln!(ssd, "</ssd:SystemStructureDescription>");

    let write = || -> std::io::Result<()> {
        if let Some(d) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(d)?;
        }
        let tmp = out.with_extension("ssp.partial");
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&tmp)?);
        let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        zip.start_file("SystemStructure.ssd", opts)?;
        zip.write_all(ssd.as_bytes())?;
        for (entry, text) in &ssv_files {
            zip.start_file(entry.as_str(), opts)?;
            zip.write_all(text.as_bytes())?;
        }
        for (entry, packed) in &files {
            zip.start_file(entry.as_str(), opts)?;
            if packed.data.is_empty() {
                zip.write_all(&std::fs::read(&packed.fmu)?)?;
            } else {
                zip.write_all(&fmu_with_resources(&packed.fmu, &packed.data)?)?;
            }
        }
        zip.finish()?;
        std::fs::rename(&tmp, out)
    };
    write().map_err(|e| format!("{}: {e}", out.display()))
}

/// The `.ssv` element of a 64-bit integer setting (`Int64`, `UInt32`,
/// `UInt64`; `value` a TOML integer or decimal text beyond `i64`). SSP 1.0's
/// `ssv:Integer` is `xs:int`, 32 bits: a value that fits is an `ssv:Integer`,
/// one beyond is an `ssv:String` of its decimal digits, which is valid SSP
/// 1.0, loses nothing, and [`load`] reads back into the variable exactly (a
/// setting of a 64-bit integer may be decimal text, as `--set` of a `UInt64`
/// above 2^63 - 1 is). An `ssv:Integer` beyond `xs:int` would break the schema
/// and be wrapped or refused by a 32-bit reader; a `String` is refused or
/// converted by another tool, never silently cut.
fn wide_integer(value: &toml::Value) -> String {
    let digits = match value {
        toml::Value::Integer(x) if i32::try_from(*x).is_ok() => return format!(r#"<ssv:Integer value="{x}"/>"#),
        toml::Value::Integer(x) => x.to_string(),
        other => other.as_str().unwrap_or_default().trim().to_string(),
    };
    format!(r#"<ssv:String value="{}"/>"#, xml_escape(&digits))
}

/// What [`export`] packs under an archive entry: an FMU, with the data files
/// `(name, file)` added to its `resources/`.
#[derive(Clone, Debug, PartialEq)]
struct Packed {
    fmu: PathBuf,
    data: Vec<(String, PathBuf)>,
}

/// The entry names of the FMU archive `fmu`.
fn fmu_entries(fmu: &Path) -> Result<Vec<String>, String> {
    let f = std::fs::File::open(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let z = zip::ZipArchive::new(f).map_err(|e| format!("{}: a unit with a file parameter must be an .fmu archive to be exported: {e}", fmu.display()))?;
    z.file_names().map(|n| n.map(|n| n.into_owned()).map_err(|e| format!("{}: {e}", fmu.display()))).collect()
}

/// The FMU archive `fmu` with each `(name, file)` of `data` added as `resources/<name>`
/// (the FMU's own entries copied unchanged).
fn fmu_with_resources(fmu: &Path, data: &[(String, PathBuf)]) -> std::io::Result<Vec<u8>> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu)?)?;
    let mut out = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for i in 0..z.len() {
        out.raw_copy_file(z.by_index_raw(i)?)?;
    }
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (name, file) in data {
        out.start_file(format!("resources/{name}"), opts)?;
        out.write_all(&std::fs::read(file)?)?;
    }
    Ok(out.finish()?.into_inner())
}

fn type_element(t: VarType) -> &'static str {
    match t {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
        VarType::Enumeration => "Integer",
        // SSP 1.0 has one integer connector type.
        VarType::Int64 | VarType::UInt64 => "Integer",
        VarType::Binary => "Binary",
    }
}

/// One end of a connection, flattened: a component's connector, or a system's own.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum Port {
    Component(String, String),
    System(String, String),
}

/// A parameter value bound in the SSD or an `.ssv` file.
struct Bound {
    unit: String,
    variable: String,
    value: toml::Value,
    /// The unit of measure it is given in, where declared.
    measure: Option<String>,
    /// Where the parameter is.
    origin: Origin,
}

/// What [`load`] collects from the system tree.
#[derive(Default)]
struct Flat {
    /// (flattened component name, FMU path relative to the root, its line in
    /// the SSD, its `[[unit]]` options from our annotation).
    components: Vec<(String, String, u32, toml::Table)>,
    /// Connections between flattened ports, start -> end, with the SSD line of the connection.
    edges: Vec<(Port, Port, u32)>,
    parameters: Vec<Bound>,
}

/// Read the SSP at `path` (an `.ssp` archive, an `.ssd` file or a folder
/// holding `SystemStructure.ssd`) as a scenario. `sidecar`: a TOML file with
/// `[simulation]`, `[algorithm]`, `[output]`, `[engine]`, `[[coupling]]` tables that
/// replace the archive's own (our annotation) and its default experiment.
pub fn load(path: &Path, sidecar: Option<&Path>) -> Result<Scenario, ScenarioError> {
    let fail = |message: String| ScenarioError { file: path.to_path_buf(), line: None, message };
    let archive = !path.is_dir() && path.extension().and_then(|e| e.to_str()) != Some("ssd");
    let (root, ssd_file) = if path.is_dir() {
        (path.to_path_buf(), path.join("SystemStructure.ssd"))
    } else if path.extension().and_then(|e| e.to_str()) == Some("ssd") {
        (path.parent().unwrap_or(Path::new(".")).to_path_buf(), path.to_path_buf())
    } else {
        let dir = crate::fmi::import::unpack(path).map_err(|e| fail(format!("not a readable SSP archive: {e}")))?;
        (dir.clone(), dir.join("SystemStructure.ssd"))
    };
    // Where messages point: for an archive, the archive and the entry
    // (`system.ssp: SystemStructure.ssd:46`), never the extraction cache.
    let entry_prefix = if archive { format!("{}: ", path.display()) } else { String::new() };
    let ssd_label = if archive { PathBuf::from(format!("{entry_prefix}SystemStructure.ssd")) } else { ssd_file.clone() };
    let text = std::fs::read_to_string(&ssd_file).map_err(|e| fail(format!("{}: {e}", ssd_label.display())))?;
    let at = |line: u32, message: String| ScenarioError { file: ssd_label.clone(), line: Some(line as usize), message };
    let doc = roxmltree::Document::parse(&text).map_err(|e| at(e.pos().row, format!("not well-formed XML: {e}")))?;
    let top = doc.root_element();
    let line = |n: roxmltree::Node| doc.text_pos_at(n.range().start).row;
    if !(top.has_tag_name((NS_SSD, "SystemStructureDescription"))) {
        return Err(at(line(top), format!("root element `{}` is not ssd:SystemStructureDescription (SSP 1.0)", top.tag_name().name())));
    }
    match top.attribute("version") {
        Some(v) if v.starts_with("1.") => {}
        v => return Err(at(line(top), format!("SSP version {v:?}: only SSP 1.x is read"))),
    }
    let system = child(top, "System").ok_or_else(|| at(line(top), "no ssd:System".into()))?;
    let mut flat = Flat::default();
    walk_system(&doc, system, "", &root, &ssd_label, &entry_prefix, &mut flat)?;

    // Connections: trace every component input back through system connectors.
    let sources: HashMap<&Port, &Port> = flat.edges.iter().map(|(a, b, _)| (b, a)).collect();
    let mut connections = Vec::new();
    for (_, end, l) in &flat.edges {
        let Port::Component(ec, ev) = end else { continue };
        let mut start = sources[end];
        let mut hops = 0;
        while let Port::System(s, c) = start {
            start = sources.get(start).copied().ok_or_else(|| {
                fail(format!("`{ec}.{ev}` is fed by connector `{c}` of system `{}`, which nothing feeds (system inputs from outside are not supported)", if s.is_empty() { "(root)" } else { s }))
            })?;
            hops += 1;
            if hops > flat.edges.len() {
                return Err(fail(format!("connections into `{ec}.{ev}` form a cycle through system connectors")));
            }
        }
        if let Port::Component(sc, sv) = start {
            connections.push(((sc.clone(), sv.clone()), (ec.clone(), ev.clone()), *l));
        }
    }

    // Every component connector a connection names exists, with the right causality.
    let mut descriptions: HashMap<&str, crate::fmi::ModelDescription> = HashMap::new();
    for (name, fmu, l, _) in &flat.components {
        let (_, md) = crate::fmi::import::read_model_description(&root.join(fmu)).map_err(|e| at(*l, format!("component `{name}`: {}", e.to_string().replace(&format!("{}/", root.display()), ""))))?;
        descriptions.insert(name.as_str(), md);
    }
    for (start, end, l) in &flat.edges {
        for (port, want) in [(start, Causality::Output), (end, Causality::Input)] {
            if let Port::Component(c, v) = port {
                match descriptions[c.as_str()].find(v) {
                    None => return Err(at(*l, format!("connection: component `{c}` has no connector `{v}` (its FMU has no such variable)"))),
                    Some(var) if var.causality != want => {
                        return Err(at(*l, format!("connection: `{c}.{v}` is a {:?} of its FMU, not an {want:?}", var.causality)))
                    }
                    Some(_) => {}
                }
            }
        }
    }

    // Units of measure where the SSP declares them: the FMU's own, no conversion.
    for p in flat.parameters.iter().filter(|p| p.measure.is_some()) {
        let declared = descriptions[p.unit.as_str()].find(&p.variable).and_then(|v| v.unit.clone());
        if declared.is_some() && declared != p.measure {
            return Err(fail(format!(
                "{}: `{}.{}` is given in `{}`, the FMU declares `{}` (unit conversion is not supported)",
                p.origin,
                p.unit,
                p.variable,
                p.measure.as_deref().unwrap_or(""),
                declared.as_deref().unwrap_or("")
            )));
        }
    }

    // The run settings: the sidecar's tables, else our annotation's, else the default experiment.
    let mut b = Scenario::builder(root.clone()).file(path);
    if let Some(annotation) = top
        .children()
        .filter(|n| n.has_tag_name((NS_SSD, "Annotations")))
        .flat_map(|a| a.children())
        .find(|n| n.has_tag_name((NS_SSC, "Annotation")) && n.attribute("type") == Some(ANNOTATION_TYPE))
    {
        // The TOML is the text of `cosim:Scenario`, so its lines are the SSD's from there on.
        let body = annotation.descendants().filter(|n| n.is_text()).find(|n| n.text().is_some_and(|t| !t.trim().is_empty()));
        let text = body.and_then(|n| n.text()).unwrap_or("");
        let first_line = body.map_or(line(annotation), line) as usize;
        crate::scenario::read_settings(&mut b, &Source { file: ssd_label.clone(), text, first_line })
            .map_err(|e| ScenarioError { message: format!("annotation {ANNOTATION_TYPE}: {}", e.message), ..e })?;
    }
    if let Some(side) = sidecar {
        let side_text = std::fs::read_to_string(side).map_err(|e| ScenarioError { file: side.to_path_buf(), line: None, message: format!("cannot read: {e}") })?;
        let t: toml::Table = toml::from_str(&side_text).map_err(|e| ScenarioError { file: side.to_path_buf(), line: None, message: e.to_string() })?;
        if let Some(k) = t.keys().find(|k| !SETTINGS_TABLES.contains(&k.as_str())) {
            return Err(ScenarioError { file: side.to_path_buf(), line: None, message: format!("`{k}`: a sidecar holds only [simulation], [algorithm], [output], [engine] and [[coupling]]") });
        }
        crate::scenario::read_settings(&mut b, &Source { file: side.to_path_buf(), text: &side_text, first_line: 1 })?;
    }
    if let Some(e) = child(top, "DefaultExperiment") {
        default_experiment(&mut b, [e.attribute("startTime"), e.attribute("stopTime")], Origin::at(&ssd_label, Some(line(e) as usize)))?;
    }
    if b.simulation.stop_time.is_none() && b.simulation.cycles.is_none() {
        return Err(fail("no stop time: the SSD has no DefaultExperiment stopTime and no sidecar gives [simulation] stop_time".into()));
    }
    // No [algorithm]: the scenario defaults apply, as for a TOML scenario
    // without one (fixed step 1e-3 s, every step recorded).

    // The units and connections, each where the SSD (or its `.ssv`) has it.
    let no_text = Source { file: ssd_label.clone(), text: "", first_line: 1 };
    for (name, fmu, l, options) in flat.components {
        let origin = Origin::at(&ssd_label, Some(l as usize));
        let mut keys = options;
        keys.insert("name".into(), toml::Value::String(name.clone()));
        keys.insert("fmu".into(), toml::Value::String(fmu));
        let raw: crate::scenario::RawUnit = toml::Value::Table(keys).try_into().map_err(|e| origin.error(format!("component `{name}`: annotation {UNIT_ANNOTATION_TYPE}: {e}")))?;
        let mut unit = crate::scenario::read_unit(raw, origin, &no_text)?;
        // In name order, as a `[unit.parameters]` table reads.
        let mut params: Vec<&Bound> = flat.parameters.iter().filter(|p| p.unit == name).collect();
        params.sort_by(|a, b| a.variable.cmp(&b.variable));
        unit.settings = params.into_iter().map(|p| Setting { variable: p.variable.clone(), value: p.value.clone(), origin: p.origin.clone() }).collect();
        b = b.unit(unit);
    }
    for ((sc, sv), (ec, ev), l) in connections {
        b = b.connection(ConnectionKeys { from: format!("{sc}.{sv}"), to: format!("{ec}.{ev}"), origin: Origin::at(&ssd_label, Some(l as usize)) });
    }
    b.build()
}

/// The `DefaultExperiment` (at `at`) `[startTime, stopTime]` where the
/// settings give no `start_time`, and neither `stop_time` nor `cycles`.
fn default_experiment(b: &mut ScenarioBuilder, times: [Option<&str>; 2], at: Origin) -> Result<(), ScenarioError> {
    let number = |name: &str, v: Option<&str>| -> Result<Option<f64>, ScenarioError> {
        match v {
            None => Ok(None),
            Some(v) => v.trim().parse::<f64>().map(Some).map_err(|_| at.error(format!("DefaultExperiment {name} = `{v}` is not a number"))),
        }
    };
    let (start, stop) = (number("startTime", times[0])?, number("stopTime", times[1])?);
    let sim = &mut b.simulation;
    let mut used = false;
    if let (Some(t), None) = (start, sim.start_time) {
        sim.start_time = Some(t);
        used = true;
    }
    if let (Some(t), None, None) = (stop, sim.stop_time, sim.cycles) {
        sim.stop_time = Some(t);
        used = true;
    }
    if used && !b.origins.contains_key("simulation") {
        b.section_at("simulation", at);
    }
    Ok(())
}

/// The `[[unit]]` options of a component from our annotation
/// ([`UNIT_ANNOTATION_TYPE`]; other annotations are other tools' and ignored),
/// as the keys of a `[[unit]]` table.
fn unit_options(component: roxmltree::Node) -> Result<toml::Table, String> {
    let mut options = toml::Table::new();
    let ours = component
        .children()
        .filter(|n| n.has_tag_name((NS_SSD, "Annotations")))
        .flat_map(|a| a.children())
        .filter(|n| n.has_tag_name((NS_SSC, "Annotation")) && n.attribute("type") == Some(UNIT_ANNOTATION_TYPE))
        .flat_map(|a| a.children())
        .filter(|n| n.has_tag_name((NS_COSIM_UNIT, "Unit")));
    for unit in ours {
        for a in unit.attributes() {
            let (key, value) = (a.name(), a.value());
            let option = match key {
                "stop_time_defined" | "isolate" | "event_mode" | "early_return" if matches!(value, "true" | "false") => toml::Value::Boolean(value == "true"),
                "timeout_s" | "rtol" | "atol" if value.parse::<f64>().is_ok_and(f64::is_finite) => toml::Value::Float(value.parse::<f64>().unwrap_or_default()),
                "kind" | "solver" => toml::Value::String(value.to_string()),
                _ => {
                    return Err(format!(
                        "annotation {UNIT_ANNOTATION_TYPE}: option {key} = \"{value}\" is not one of: stop_time_defined, isolate, event_mode, early_return = \"true\" | \"false\"; timeout_s, rtol, atol = a number; kind, solver = a name"
                    ))
                }
            };
            options.insert(key.to_string(), option);
        }
    }
    Ok(options)
}

/// The attributes of our unit annotation ([`UNIT_ANNOTATION_TYPE`]) for the
/// `[[unit]]` options of `u` that differ from their defaults, each as
/// ` key="value"` (empty when all are defaults). [`unit_options`] reads them
/// back into the same `[[unit]]` keys, which the TOML reader's unit function
/// and the rules check as they check a file's.
fn unit_option_attributes(u: &UnitDecl) -> String {
    crate::scenario::unit_options(u)
        .into_iter()
        .map(|(key, value)| match value {
            toml::Value::String(text) => format!(r#" {key}="{}""#, xml_escape(&text)),
            toml::Value::Float(x) => format!(r#" {key}="{x:?}""#),
            other => format!(r#" {key}="{other}""#),
        })
        .collect()
}

/// A message about `scenario`, which [`load`] read from the SSP system at
/// `path`: for an archive, paths inside its extraction folder become
/// `system.ssp: ` and the entry (the FMU of a component, as the archive names it).
pub fn relabel(scenario: &Scenario, path: &Path, message: &str) -> String {
    let archive = !path.is_dir() && path.extension().and_then(|e| e.to_str()) != Some("ssd");
    match archive {
        true => message.replace(&format!("{}/", scenario.dir.display()), &format!("{}: ", path.display())),
        false => message.to_string(),
    }
}

fn child<'a, 'i>(n: roxmltree::Node<'a, 'i>, name: &str) -> Option<roxmltree::Node<'a, 'i>> {
    n.children().find(|c| c.has_tag_name((NS_SSD, name)))
}

/// Collect the components, connections and parameters of `system` (path
/// `prefix`, empty for the root) and of the systems inside it.
/// `ssd_file`: the SSD as messages name it; `entry_prefix`: what names the
/// archive before an entry in messages (`system.ssp: `, empty outside an archive).
fn walk_system(doc: &roxmltree::Document, system: roxmltree::Node, prefix: &str, root: &Path, ssd_file: &Path, entry_prefix: &str, flat: &mut Flat) -> Result<(), ScenarioError> {
    let line = |n: roxmltree::Node| doc.text_pos_at(n.range().start).row;
    let at = |n: roxmltree::Node, message: String| ScenarioError { file: ssd_file.to_path_buf(), line: Some(line(n) as usize), message };
    let sys_name = system.attribute("name").unwrap_or("");
    if child(system, "SignalDictionaries").is_some() {
        return Err(at(system, format!("system `{sys_name}`: signal dictionaries are not supported")));
    }
    // Component names are flattened with `_` (unit names may not contain `.`).
    let flat_name = |name: &str| if prefix.is_empty() { name.to_string() } else { format!("{}_{name}", prefix.replace('/', "_")) };
    let sub_path = |name: &str| if prefix.is_empty() { name.to_string() } else { format!("{prefix}/{name}") };
    let mut kinds: HashMap<&str, bool> = HashMap::new(); // element name -> is a component
    if let Some(elements) = child(system, "Elements") {
        for e in elements.children().filter(|n| n.is_element()) {
            let name = e.attribute("name").ok_or_else(|| at(e, "element without a name".into()))?;
            match e.tag_name().name() {
                "Component" => {
                    let kind = e.attribute("type").unwrap_or(FMU_TYPE);
                    if kind != FMU_TYPE {
                        return Err(at(e, format!("component `{name}` is of type `{kind}`: only FMUs ({FMU_TYPE}) are supported")));
                    }
                    if let Some(i) = e.attribute("implementation").filter(|i| *i != "any" && *i != "CoSimulation") {
                        return Err(at(e, format!("component `{name}`: implementation `{i}` is not supported (co-simulation FMUs only)")));
                    }
                    let source = e.attribute("source").ok_or_else(|| at(e, format!("component `{name}` has no source")))?;
                    let fmu = root.join(source);
                    if !fmu.exists() {
                        let looked = if entry_prefix.is_empty() { format!(" (looked for {})", fmu.display()) } else { " in the archive".to_string() };
                        return Err(at(e, format!("component `{name}`: source `{source}` not found{looked}")));
                    }
                    let unit = flat_name(name);
                    if flat.components.iter().any(|c| c.0 == unit) {
                        return Err(at(e, format!("component `{name}` flattens to `{unit}`, which another component already has")));
                    }
                    let options = unit_options(e).map_err(|m| at(e, format!("component `{name}`: {m}")))?;
                    flat.components.push((unit.clone(), source.to_string(), line(e), options));
                    read_bindings(doc, e, root, ssd_file, entry_prefix, |var| Some((unit.clone(), var.to_string())), &mut flat.parameters)?;
                    kinds.insert(name, true);
                }
                "System" => {
                    walk_system(doc, e, &sub_path(name), root, ssd_file, entry_prefix, flat)?;
                    kinds.insert(name, false);
                }
                other => return Err(at(e, format!("`{other}` elements (`{name}`) are not supported"))),
            }
        }
    }
    // Parameters bound on the system itself: `element.variable` below it.
    let components: Vec<String> = flat.components.iter().map(|c| c.0.clone()).collect();
    read_bindings(
        doc,
        system,
        root,
        ssd_file,
        entry_prefix,
        |name| {
            let (element, var) = name.rsplit_once('.')?;
            let unit = flat_name(&element.replace('.', "_"));
            components.contains(&unit).then(|| (unit, var.to_string()))
        },
        &mut flat.parameters,
    )?;
    if let Some(conns) = child(system, "Connections") {
        for c in conns.children().filter(|n| n.has_tag_name((NS_SSD, "Connection"))) {
            if let Some(t) = c.children().find(|n| n.is_element() && n.tag_name().name().ends_with("Transformation")) {
                return Err(at(t, format!("connection transformations (`{}`) are not supported", t.tag_name().name())));
            }
            let port = |element: Option<&str>, connector: Option<&str>| -> Result<Port, ScenarioError> {
                let connector = connector.ok_or_else(|| at(c, "connection without a connector".into()))?.to_string();
                Ok(match element {
                    None => Port::System(prefix.to_string(), connector),
                    Some(e) => match kinds.get(e) {
                        Some(true) => Port::Component(flat_name(e), connector),
                        Some(false) => Port::System(sub_path(e), connector),
                        None => return Err(at(c, format!("connection names element `{e}`, which system `{sys_name}` does not have"))),
                    },
                })
            };
            let start = port(c.attribute("startElement"), c.attribute("startConnector"))?;
            let end = port(c.attribute("endElement"), c.attribute("endConnector"))?;
            if flat.edges.iter().any(|(_, e, _)| *e == end) {
                return Err(at(c, format!("{end:?} is fed by two connections")));
            }
            flat.edges.push((start, end, line(c)));
        }
    }
    Ok(())
}

/// The parameter bindings of `element` (inline parameter sets and `.ssv`
/// files); `target` maps a parameter name to `(unit, variable)`.
fn read_bindings(
    doc: &roxmltree::Document,
    element: roxmltree::Node,
    root: &Path,
    ssd_file: &Path,
    entry_prefix: &str,
    target: impl Fn(&str) -> Option<(String, String)>,
    out: &mut Vec<Bound>,
) -> Result<(), ScenarioError> {
    let line = |n: roxmltree::Node| doc.text_pos_at(n.range().start).row;
    let at = |n: roxmltree::Node, message: String| ScenarioError { file: ssd_file.to_path_buf(), line: Some(line(n) as usize), message };
    let Some(bindings) = child(element, "ParameterBindings") else { return Ok(()) };
    for b in bindings.children().filter(|n| n.has_tag_name((NS_SSD, "ParameterBinding"))) {
        if let Some(t) = b.attribute("type").filter(|t| *t != "application/x-ssp-parameter-set") {
            return Err(at(b, format!("parameter binding of type `{t}` is not supported")));
        }
        if child(b, "ParameterMapping").is_some() {
            return Err(at(b, "parameter mappings are not supported".into()));
        }
        if b.attribute("sourceBase") == Some("component") {
            return Err(at(b, "parameter bindings with sourceBase=\"component\" are not supported".into()));
        }
        let prefix = b.attribute("prefix").unwrap_or("");
        let mut sets: Vec<(String, String)> = Vec::new(); // (file label, xml text)
        if let Some(src) = b.attribute("source") {
            let file = root.join(src);
            let text = std::fs::read_to_string(&file).map_err(|e| at(b, format!("parameter values `{src}`: {e}")))?;
            sets.push((format!("{entry_prefix}{src}"), text));
        }
        let inline: Vec<_> = child(b, "ParameterValues").into_iter().flat_map(|v| v.children()).filter(|n| n.has_tag_name((NS_SSV, "ParameterSet"))).collect();
        for set in inline {
            sets.push((format!("{}:{}", ssd_file.display(), line(set)), doc.input_text()[set.range()].to_string()));
        }
        for (label, text) in sets {
            // An inline set is re-parsed on its own; its namespace prefixes are declared on the SSD root.
            let wrapped = if text.contains("xmlns:ssv") { text.clone() } else { text.replacen("<ssv:ParameterSet", &format!("<ssv:ParameterSet xmlns:ssv=\"{NS_SSV}\""), 1) };
            let set_doc = roxmltree::Document::parse(&wrapped).map_err(|e| at(b, format!("{label}: not well-formed XML: {e}")))?;
            let params = set_doc.root_element().children().filter(|n| n.has_tag_name((NS_SSV, "Parameters"))).flat_map(|p| p.children());
            for p in params.filter(|n| n.has_tag_name((NS_SSV, "Parameter"))) {
                let pline = set_doc.text_pos_at(p.range().start).row;
                let origin = Origin::at(&label, Some(pline as usize));
                let name = p.attribute("name").unwrap_or("");
                let name = name.strip_prefix(prefix).unwrap_or(name);
                let (unit, var) = target(name).ok_or_else(|| at(b, format!("{origin}: parameter `{name}` names no component variable")))?;
                let v = p.children().find(|n| n.is_element()).ok_or_else(|| at(b, format!("{origin}: parameter `{name}` has no value")))?;
                let raw = v.attribute("value").unwrap_or("");
                let bad = |what: &str| at(b, format!("{origin}: parameter `{name}` = `{raw}` is not a{what}"));
                let value = match v.tag_name().name() {
                    "Real" => toml::Value::Float(raw.trim().parse().map_err(|_| bad(" number"))?),
                    // Beyond i64 (another tool's UInt64 in an Integer): decimal text, as `--set` takes it.
                    "Integer" => match raw.trim().parse() {
                        Ok(x) => toml::Value::Integer(x),
                        Err(_) if raw.trim().parse::<u64>().is_ok() => toml::Value::String(raw.trim().to_string()),
                        Err(_) => return Err(bad("n integer")),
                    },
                    "Binary" => toml::Value::String(raw.trim().to_string()),
                    "Boolean" => toml::Value::Boolean(match raw.trim() {
                        "true" | "1" => true,
                        "false" | "0" => false,
                        _ => return Err(bad(" Boolean")),
                    }),
                    "String" => toml::Value::String(raw.to_string()),
                    other => return Err(at(b, format!("{origin}: parameter `{name}` of type {other} is not supported"))),
                };
                out.push(Bound { unit, variable: var, value, measure: v.attribute("unit").map(str::to_string), origin });
            }
        }
    }
    Ok(())
}
