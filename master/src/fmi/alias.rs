//! FMI 3.0 `<Alias>` elements (FMI 3.0 section 2.4.7.6): other names of a
//! variable, each with its own description and `displayUnit`, read from the
//! description's text. `fmi-schema` does not keep them yet; this small reader
//! stands in until it does, and [`super::md`] makes each alias a variable of
//! its own name (same value reference, type and causality).
//!
//! Architecture invariant: no `unsafe`, no I/O; reads nothing but the
//! `<Alias>` children of `<ModelVariables>`' variables; never panics on input
//! (a text that is not XML has no aliases: `fmi-schema` reports it).

#![deny(unsafe_code)]

/// One `<Alias>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Alias {
    /// The variable it names (its `name`).
    pub of: String,
    /// The alias `name`.
    pub name: String,
    /// Its `description`, if any.
    pub description: Option<String>,
    /// Its `displayUnit`, if any.
    pub display_unit: Option<String>,
}

/// Every `<Alias>` of the variables in `xml` (an FMI 3.0 `modelDescription.xml`), in file order.
pub fn read(xml: &str) -> Vec<Alias> {
    let Ok(doc) = roxmltree::Document::parse(xml) else { return Vec::new() };
    let Some(vars) = doc.root_element().children().find(|n| n.has_tag_name("ModelVariables")) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for v in vars.children().filter(|n| n.is_element()) {
        let Some(of) = v.attribute("name") else { continue };
        for a in v.children().filter(|n| n.has_tag_name("Alias")) {
            let Some(name) = a.attribute("name") else { continue };
            out.push(Alias {
                of: of.to_string(),
                name: name.to_string(),
                description: a.attribute("description").map(str::to_string),
                display_unit: a.attribute("displayUnit").map(str::to_string),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn reads_the_reference_bouncing_balls_alias() {
        // The Reference FMU BouncingBall 3.0 (fmi-schema/tests/data/fmi3, BSD-2-Clause).
        let a = super::read(include_str!("../../../fmi-schema/tests/data/fmi3/BouncingBall.xml"));
        assert_eq!(a.len(), 1);
        assert_eq!((a[0].of.as_str(), a[0].name.as_str()), ("h", "h_ft"));
        assert_eq!(a[0].display_unit.as_deref(), Some("ft"));
        assert_eq!(a[0].description.as_deref(), Some("Position in feet"));
        assert!(super::read("not xml").is_empty());
    }
}
