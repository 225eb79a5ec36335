//! # fmi-schema: the FMI model description as typed data
//!
//! `modelDescription.xml` read into Rust types ([`fmi2::read`],
//! [`fmi3::read`]) and written back ([`fmi2::write`], [`fmi3::write`]), for
//! the importer (`cosim`) and the exporter (`fmu-export`) alike, so both
//! sides speak the same enums and structs.
//!
//! Layout: one module per standard version ([`fmi2`], [`fmi3`]), each with
//! only what differs between the versions; what they share (the unit,
//! log-category and default-experiment elements, enumeration items, the root
//! attributes, dependencies, with their reader and writer) is declared once
//! and re-exported by both; the enumerations on which FMI 2.0 and 3.0 agree
//! ([`Variability`], [`Initial`], [`VariableNamingConvention`]) and the
//! attribute groups of the type elements ([`RealAttributes`],
//! [`IntegerAttributes`]) are at the crate root. [`fmi_version`] tells which module to use for a given file.
//! [`uri`]: the `file:` URIs FMI passes (`fmuResourceLocation`), encoded and
//! decoded in one place for both sides.
//!
//! ```
//! use fmi_schema::fmi2::{self, Causality};
//! let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{0}">
//!   <CoSimulation modelIdentifier="m" canGetAndSetFMUstate="true"/>
//!   <ModelVariables>
//!     <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
//!   </ModelVariables>
//! </fmiModelDescription>"#;
//! let md = fmi2::read(xml)?;
//! assert_eq!(md.model_variables[0].causality, Causality::Input);
//! assert!(md.co_simulation.as_ref().unwrap().can_get_and_set_fmu_state);
//! assert_eq!(fmi2::read(&fmi2::write(&md))?, md);
//! let bad = fmi2::read(&xml.replace("input", "inptu")).unwrap_err();
//! assert_eq!(bad.to_string(), r#"line 4, ModelVariables > ScalarVariable "u": causality="inptu" is not one of parameter, calculatedParameter, input, output, local, independent"#);
//! # Ok::<(), fmi_schema::Error>(())
//! ```
//!
//! Architecture invariant: no `unsafe`, no I/O (the reader takes a `&str`,
//! the writer returns a `String`), and no panics on any input: every problem
//! of a file is an [`Error`] naming the element, attribute and line.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod attributes;
mod common;
mod error;
pub mod fmi2;
pub mod fmi3;
pub mod uri;
mod xml;

pub use attributes::{IntegerAttributes, RealAttributes};
pub use common::{About, Initial, Variability, VariableNamingConvention};
pub use error::Error;

/// The `fmiVersion` attribute of the root element (`None` when it has none),
/// without reading the rest: which of the version modules can read the file.
pub fn fmi_version(xml: &str) -> Result<Option<String>, Error> {
    let root = xml::root_start(xml)?;
    Ok(root.attr("fmiVersion").map(str::to_string))
}
