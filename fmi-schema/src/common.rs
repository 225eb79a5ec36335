//! What FMI 2.0 and FMI 3.0 share, declared once with its reader and writer:
//! the enumerations on which they agree (same XML values, same meaning), the
//! elements of the same schema in both (`<UnitDefinitions>`,
//! `<LogCategories>`, `<DefaultExperiment>`, the items of an enumeration
//! type, `<SourceFiles>`), the root element's check and attributes, and the
//! `dependencies`/`dependenciesKind` pair of a `<ModelStructure>` unknown.
//! The version modules re-export these types under their own paths and keep
//! only what differs (how a variable and a type are written, what an unknown
//! names: a 1-based index in FMI 2.0, a value reference in FMI 3.0).
//!
//! Must never: hold anything on which the two standards differ (element or
//! attribute names, defaults, value ranges).

use crate::xml::{self, Element, Tag, Writer, DOUBLE, INT};
use crate::Error;
use std::fmt;

/// An enumeration-valued attribute: the variants and their XML values in the
/// order of the standard. Generates `ALL`, `as_str`, `from_xml`, `Display`
/// and `values` (the XML values as the reader's messages list them).
macro_rules! xml_enum {
    ($(#[$m:meta])* pub enum $name:ident { $($(#[$vm:meta])* $v:ident = $s:literal,)+ }) => {
        $(#[$m])*
        #[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
        pub enum $name {
            $($(#[$vm])* $v,)+
        }

        impl $name {
            /// Every value, in the order of the standard.
            pub const ALL: [$name; [$($s),+].len()] = [$($name::$v),+];

            /// The XML value.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($name::$v => $s,)+
                }
            }

            /// The value with XML text `s`, if any.
            pub fn from_xml(s: &str) -> Option<Self> {
                Self::ALL.into_iter().find(|v| v.as_str() == s)
            }

            /// The XML values, comma-separated, for the reader's messages.
            #[allow(dead_code)]
            pub(crate) fn values() -> String {
                Self::ALL.map(Self::as_str).join(", ")
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.pad(self.as_str())
            }
        }
    };
}
pub(crate) use xml_enum;

xml_enum! {
    /// `variability` of a variable (FMI 2.0.4 section 2.2.7, FMI 3.0 section 2.4.7.4).
    #[derive(Default)]
    pub enum Variability {
        /// `constant`: the value never changes.
        Constant = "constant",
        /// `fixed`: fixed after initialization.
        Fixed = "fixed",
        /// `tunable`: constant between events, may be changed by the environment.
        Tunable = "tunable",
        /// `discrete`: changes only at events.
        Discrete = "discrete",
        /// `continuous` (the default): may change at any time; only Real variables.
        #[default]
        Continuous = "continuous",
    }
}

xml_enum! {
    /// `initial` of a variable: how its start value is used (FMI 2.0.4 section 2.2.7).
    pub enum Initial {
        /// `exact`: initialized with the start value.
        Exact = "exact",
        /// `approx`: the start value is a guess for an iteration.
        Approx = "approx",
        /// `calculated`: computed from other variables.
        Calculated = "calculated",
    }
}

xml_enum! {
    /// `variableNamingConvention` of the model description.
    #[derive(Default)]
    pub enum VariableNamingConvention {
        /// `flat` (the default): any name.
        #[default]
        Flat = "flat",
        /// `structured`: names such as `a.b[3].c`.
        Structured = "structured",
    }
}

xml_enum! {
    /// `dependenciesKind` of one dependency in `<ModelStructure>` (FMI 2.0.4 section 2.2.8, FMI 3.0 section 2.4.8).
    pub enum DependencyKind {
        /// `dependent`: no particular structure.
        Dependent = "dependent",
        /// `constant`: a constant factor.
        Constant = "constant",
        /// `fixed`: a factor fixed after initialization.
        Fixed = "fixed",
        /// `tunable`: a factor that changes only when tunable parameters change.
        Tunable = "tunable",
        /// `discrete`: a factor that changes only at events.
        Discrete = "discrete",
    }
}

/// `<Unit>` of `<UnitDefinitions>`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Unit {
    /// `name`, e.g. `N.m`.
    pub name: String,
    /// `<BaseUnit>`: the unit in SI base units.
    pub base_unit: Option<BaseUnit>,
    /// `<DisplayUnit>`s.
    pub display_units: Vec<DisplayUnit>,
}

/// `<BaseUnit>`: `factor * (kg^kg m^m s^s A^A K^K mol^mol cd^cd rad^rad) + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseUnit {
    /// Exponent of kg.
    pub kg: i32,
    /// Exponent of m.
    pub m: i32,
    /// Exponent of s.
    pub s: i32,
    /// Exponent of A.
    pub a: i32,
    /// Exponent of K.
    pub k: i32,
    /// Exponent of mol.
    pub mol: i32,
    /// Exponent of cd.
    pub cd: i32,
    /// Exponent of rad.
    pub rad: i32,
    /// `factor` (default 1).
    pub factor: f64,
    /// `offset` (default 0).
    pub offset: f64,
}

impl Default for BaseUnit {
    fn default() -> Self {
        BaseUnit { kg: 0, m: 0, s: 0, a: 0, k: 0, mol: 0, cd: 0, rad: 0, factor: 1.0, offset: 0.0 }
    }
}

/// The exponent attributes of `<BaseUnit>`, in the standard's order.
const EXPONENTS: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

impl BaseUnit {
    /// Exponents in the standard's order kg, m, s, A, K, mol, cd, rad.
    pub fn exponents(&self) -> [i32; 8] {
        [self.kg, self.m, self.s, self.a, self.k, self.mol, self.cd, self.rad]
    }

    /// A base unit with these exponents (kg, m, s, A, K, mol, cd, rad), factor 1, offset 0.
    pub fn from_exponents(e: [i32; 8]) -> BaseUnit {
        BaseUnit { kg: e[0], m: e[1], s: e[2], a: e[3], k: e[4], mol: e[5], cd: e[6], rad: e[7], ..BaseUnit::default() }
    }
}

/// `<DisplayUnit>`: `display = factor * unit + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct DisplayUnit {
    /// `name`.
    pub name: String,
    /// `factor` (default 1).
    pub factor: f64,
    /// `offset` (default 0).
    pub offset: f64,
}

/// `<Category>` of `<LogCategories>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Category {
    /// `name`, as passed to `fmi2SetDebugLogging` / `fmi3SetDebugLogging`.
    pub name: String,
    /// `description`.
    pub description: Option<String>,
}

/// `<DefaultExperiment>`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct DefaultExperiment {
    /// `startTime` (s).
    pub start_time: Option<f64>,
    /// `stopTime` (s).
    pub stop_time: Option<f64>,
    /// `tolerance` (relative).
    pub tolerance: Option<f64>,
    /// `stepSize` (s).
    pub step_size: Option<f64>,
}

/// An enumeration type (FMI 2.0 `<SimpleType><Enumeration>`, FMI 3.0
/// `<EnumerationType>`); `V` is the type of its item values (`xs:int` in
/// FMI 2.0, `xs:long` in FMI 3.0).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct EnumerationType<V = i32> {
    /// `quantity`.
    pub quantity: Option<String>,
    /// `<Item>`s.
    pub items: Vec<Item<V>>,
}

/// `<Item>` of an enumeration type.
#[derive(Clone, Debug, PartialEq)]
pub struct Item<V = i32> {
    /// `name`.
    pub name: String,
    /// `value`.
    pub value: V,
    /// `description`.
    pub description: Option<String>,
}

/// The descriptive attributes of the root element that both versions have
/// (FMI 2.0.4 section 2.2.1, FMI 3.0 section 2.4.1), read and written in
/// this order after `modelName` and the version's identity (FMI 2.0's
/// `guid`, FMI 3.0's `instantiationToken`); declared once for both.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct About {
    /// `description`.
    pub description: Option<String>,
    /// `author`.
    pub author: Option<String>,
    /// `version` (of the model).
    pub version: Option<String>,
    /// `copyright`.
    pub copyright: Option<String>,
    /// `license`.
    pub license: Option<String>,
    /// `generationTool`.
    pub generation_tool: Option<String>,
    /// `generationDateAndTime`.
    pub generation_date_and_time: Option<String>,
    /// `variableNamingConvention`.
    pub variable_naming_convention: Option<VariableNamingConvention>,
}

/// The root element of `xml`, which must be `<fmiModelDescription>` with an
/// `fmiVersion` starting with `major` (`"2."`, `"3."`), and that version.
pub(crate) fn read_root(xml: &str, major: &str, expected: &'static str) -> Result<(Element, String), Error> {
    let root = xml::parse(xml)?;
    if root.name != "fmiModelDescription" {
        return Err(Error::NotAModelDescription { found: root.name, line: root.line });
    }
    let version = root.attr("fmiVersion").unwrap_or("unknown").to_string();
    if !version.starts_with(major) {
        return Err(Error::UnsupportedVersion { found: version, expected });
    }
    Ok((root, version))
}

/// `modelName`, the identity attribute named `identity` and the [`About`]
/// attributes of `root`.
pub(crate) fn read_header(root: &Element, identity: &'static str) -> Result<(String, String, About), Error> {
    let about = About {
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
            &VariableNamingConvention::values(),
        )?,
    };
    Ok((root.required("modelName")?.to_string(), root.required(identity)?.to_string(), about))
}

/// The root start tag: `fmiVersion`, `modelName`, the identity attribute
/// (named `identity`, of value `token`) and the [`About`] attributes present.
pub(crate) fn write_header(fmi_version: &str, model_name: &str, identity: &str, token: &str, about: &About) -> Tag {
    Tag::new("fmiModelDescription")
        .attr("fmiVersion", fmi_version)
        .attr("modelName", model_name)
        .attr(identity, token)
        .opt("description", about.description.as_deref())
        .opt("author", about.author.as_deref())
        .opt("version", about.version.as_deref())
        .opt("copyright", about.copyright.as_deref())
        .opt("license", about.license.as_deref())
        .opt("generationTool", about.generation_tool.as_deref())
        .opt("generationDateAndTime", about.generation_date_and_time.as_deref())
        .opt("variableNamingConvention", about.variable_naming_convention.map(|v| v.as_str()))
}

/// `<UnitDefinitions>`: its `<Unit>`s (none when absent).
pub(crate) fn read_units(root: &Element) -> Result<Vec<Unit>, Error> {
    match root.child("UnitDefinitions")? {
        None => Ok(Vec::new()),
        Some(e) => e.children_named("Unit").map(read_unit).collect(),
    }
}

/// `<LogCategories>` and `<DefaultExperiment>`, each when present.
pub(crate) fn read_log_categories_and_experiment(root: &Element) -> Result<(Vec<Category>, Option<DefaultExperiment>), Error> {
    let categories = match root.child("LogCategories")? {
        None => Vec::new(),
        Some(e) => e
            .children_named("Category")
            .map(|c| Ok(Category { name: c.required("name")?.to_string(), description: c.string("description") }))
            .collect::<Result<_, Error>>()?,
    };
    let experiment = match root.child("DefaultExperiment")? {
        None => None,
        Some(e) => Some(DefaultExperiment {
            start_time: e.scalar("startTime", &DOUBLE)?,
            stop_time: e.scalar("stopTime", &DOUBLE)?,
            tolerance: e.scalar("tolerance", &DOUBLE)?,
            step_size: e.scalar("stepSize", &DOUBLE)?,
        }),
    };
    Ok((categories, experiment))
}

/// A `<Unit>` (FMI 3.0's `inverse` display units are not kept).
fn read_unit(e: &Element) -> Result<Unit, Error> {
    let base_unit = match e.child("BaseUnit")? {
        None => None,
        Some(b) => {
            let mut exp = [0; 8];
            for (x, name) in exp.iter_mut().zip(EXPONENTS) {
                *x = b.scalar(name, &INT)?.unwrap_or(0);
            }
            Some(BaseUnit {
                factor: b.scalar("factor", &DOUBLE)?.unwrap_or(1.0),
                offset: b.scalar("offset", &DOUBLE)?.unwrap_or(0.0),
                ..BaseUnit::from_exponents(exp)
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

/// A list element when it has items: `<name>`, each item, `</name>`.
pub(crate) fn write_list<T>(w: &mut Writer, name: &str, items: &[T], mut item: impl FnMut(&mut Writer, &T)) {
    if !items.is_empty() {
        w.start(Tag::new(name));
        for i in items {
            item(w, i);
        }
        w.end(name);
    }
}

/// `<UnitDefinitions>` when there are units.
pub(crate) fn write_units(w: &mut Writer, units: &[Unit]) {
    write_list(w, "UnitDefinitions", units, write_unit);
}

/// `<LogCategories>` and `<DefaultExperiment>`, each when present.
pub(crate) fn write_log_categories_and_experiment(w: &mut Writer, categories: &[Category], experiment: Option<&DefaultExperiment>) {
    write_list(w, "LogCategories", categories, |w, c| {
        w.empty(Tag::new("Category").attr("name", &c.name).opt("description", c.description.as_deref()))
    });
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

fn write_unit(w: &mut Writer, u: &Unit) {
    let tag = Tag::new("Unit").attr("name", &u.name);
    if u.base_unit.is_none() && u.display_units.is_empty() {
        w.empty(tag);
        return;
    }
    w.start(tag);
    if let Some(b) = &u.base_unit {
        let mut t = Tag::new("BaseUnit");
        for (name, x) in EXPONENTS.into_iter().zip(b.exponents()) {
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

impl<V> EnumerationType<V> {
    /// The `quantity` and the `<Item>`s of element `e`; `value` reads an item's `value`.
    pub(crate) fn read(e: &Element, value: &xml::Scalar<V>) -> Result<Self, Error> {
        let items = e
            .children_named("Item")
            .map(|i| {
                Ok(Item {
                    name: i.required("name")?.to_string(),
                    value: i.required_scalar("value", value)?,
                    description: i.string("description"),
                })
            })
            .collect::<Result<_, Error>>()?;
        Ok(EnumerationType { quantity: e.string("quantity"), items })
    }
}

impl<V: fmt::Display> EnumerationType<V> {
    /// `tag` (the enumeration element, named `name`) with `quantity`, and the items.
    pub(crate) fn write(&self, w: &mut Writer, tag: Tag, name: &str) {
        let tag = tag.opt("quantity", self.quantity.as_deref());
        if self.items.is_empty() {
            w.empty(tag);
            return;
        }
        w.start(tag);
        for i in &self.items {
            w.empty(Tag::new("Item").attr("name", &i.name).attr("value", &i.value.to_string()).opt("description", i.description.as_deref()));
        }
        w.end(name);
    }
}

/// `<SourceFiles>` of an interface element: the `name` of each `<File>`.
pub(crate) fn read_source_files(e: &Element) -> Result<Vec<String>, Error> {
    match e.child("SourceFiles")? {
        None => Ok(Vec::new()),
        Some(s) => s.children_named("File").map(|f| f.required("name").map(str::to_string)).collect(),
    }
}

/// An interface element (`tag`, named `name`), with its `<SourceFiles>` when there are any.
pub(crate) fn write_with_source_files(w: &mut Writer, name: &str, tag: Tag, files: &[String]) {
    if files.is_empty() {
        w.empty(tag);
        return;
    }
    w.start(tag);
    write_list(w, "SourceFiles", files, |w, f| w.empty(Tag::new("File").attr("name", f)));
    w.end(name);
}

/// The `dependencies` and `dependenciesKind` of an unknown: `dependencies`
/// read with `dependency` (`what` names the items in the message), each
/// checked by `known` (`Err` with the message's tail for one it refuses), and
/// the two lists of the same length.
pub(crate) type Dependencies = (Option<Vec<u32>>, Option<Vec<DependencyKind>>);

pub(crate) fn read_dependencies(e: &Element, what: &str, known: impl Fn(u32) -> Result<(), String>) -> Result<Dependencies, Error> {
    let dependencies = e.list("dependencies", |t| t.parse::<u32>().ok(), what)?;
    for &d in dependencies.iter().flatten() {
        known(d).map_err(|m| e.invalid("dependencies", e.attr("dependencies").unwrap_or(""), m))?;
    }
    let dependencies_kind = e.list("dependenciesKind", DependencyKind::from_xml, &DependencyKind::values())?;
    match (&dependencies, &dependencies_kind) {
        (None, Some(_)) => return Err(e.error("dependenciesKind without dependencies")),
        (Some(d), Some(k)) if d.len() != k.len() => {
            return Err(e.error(format!("{} dependencies but {} dependenciesKind", d.len(), k.len())));
        }
        _ => {}
    }
    Ok((dependencies, dependencies_kind))
}

/// Space-separated items.
pub(crate) fn join<T>(items: &[T], f: impl Fn(&T) -> String) -> String {
    items.iter().map(f).collect::<Vec<_>>().join(" ")
}

/// `tag` with `dependencies` and `dependenciesKind` when present.
pub(crate) fn write_dependencies(tag: Tag, dependencies: &Option<Vec<u32>>, kinds: &Option<Vec<DependencyKind>>) -> Tag {
    tag.opt("dependencies", dependencies.as_ref().map(|d| join(d, u32::to_string)).as_deref())
        .opt("dependenciesKind", kinds.as_ref().map(|k| join(k, |x| x.as_str().to_string())).as_deref())
}

/// The attributes of an interface element (`<CoSimulation>`, `<ModelExchange>`)
/// listed once, in the schema's order, for its reader and its writer: each
/// field with its kind (`required` string, `flag` with default `false`,
/// `uint`/`int` with default 0 and always written, optional `double`) and its
/// XML name. Fields not listed (`source_files`) keep their default in
/// `read_attributes` and are not written by `write_attributes`.
macro_rules! interface_attributes {
    ($ty:ident { $($field:ident: $kind:ident $xml:literal,)+ }) => {
        impl $ty {
            #[allow(clippy::needless_update)]
            pub(crate) fn read_attributes(e: &$crate::xml::Element) -> Result<$ty, $crate::Error> {
                Ok($ty { $($field: interface_attributes!(@read $kind e $xml),)+ ..$ty::default() })
            }

            pub(crate) fn write_attributes(&self, tag: $crate::xml::Tag) -> $crate::xml::Tag {
                $(let tag = interface_attributes!(@write $kind tag $xml self.$field);)+
                tag
            }
        }
    };
    (@read required $e:ident $xml:literal) => { $e.required($xml)?.to_string() };
    (@read flag $e:ident $xml:literal) => { $e.flag($xml)? };
    (@read uint $e:ident $xml:literal) => { $e.scalar($xml, &$crate::xml::UINT)?.unwrap_or(0) };
    (@read int $e:ident $xml:literal) => { $e.scalar($xml, &$crate::xml::INT)?.unwrap_or(0) };
    (@read double $e:ident $xml:literal) => { $e.scalar($xml, &$crate::xml::DOUBLE)? };
    (@write required $t:ident $xml:literal $v:expr) => { $t.attr($xml, &$v) };
    (@write flag $t:ident $xml:literal $v:expr) => { $t.flag($xml, $v) };
    (@write uint $t:ident $xml:literal $v:expr) => { $t.attr($xml, &$v.to_string()) };
    (@write int $t:ident $xml:literal $v:expr) => { $t.attr($xml, &$v.to_string()) };
    (@write double $t:ident $xml:literal $v:expr) => { $t.double($xml, $v) };
}
pub(crate) use interface_attributes;
