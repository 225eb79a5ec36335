//! The attribute groups a type element shares between a `<SimpleType>` and a
//! variable, declared once with their reader and writer: `fmi2RealAttributes`
//! and `fmi2IntegerAttributes` of `fmi2AttributeGroups.xsd` (FMI 2.0.4
//! section 2.2.3). FMI 3.0 has the same real group (`fmi3RealBaseAttributes`
//! and `fmi3Float64Attributes` of its `Float32`/`Float64`), which
//! [`crate::fmi3`] reads and writes with [`RealAttributes`]; its integer types
//! take `min`/`max` in each type's own range, so they have their own
//! `fmi3::IntegerAttributes` (one `i128` range for `Int8` .. `UInt64`).

use crate::xml::{Element, Tag, BOOL, DOUBLE, INT};
use crate::Error;

/// `RealAttributes`: what a `<Real>` type element says of its values, on a
/// simple type and on a variable alike.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RealAttributes {
    /// `quantity`.
    pub quantity: Option<String>,
    /// `unit`.
    pub unit: Option<String>,
    /// `displayUnit`.
    pub display_unit: Option<String>,
    /// `relativeQuantity`.
    pub relative_quantity: Option<bool>,
    /// `min`.
    pub min: Option<f64>,
    /// `max`.
    pub max: Option<f64>,
    /// `nominal`.
    pub nominal: Option<f64>,
    /// `unbounded`.
    pub unbounded: Option<bool>,
}

/// `IntegerAttributes`: `quantity`, `min` and `max` of an `<Integer>` (and, on
/// a variable, of an `<Enumeration>`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct IntegerAttributes {
    /// `quantity`.
    pub quantity: Option<String>,
    /// `min`.
    pub min: Option<i32>,
    /// `max`.
    pub max: Option<i32>,
}

impl RealAttributes {
    pub(crate) fn read(e: &Element) -> Result<RealAttributes, Error> {
        Ok(RealAttributes {
            quantity: e.string("quantity"),
            unit: e.string("unit"),
            display_unit: e.string("displayUnit"),
            relative_quantity: e.scalar("relativeQuantity", &BOOL)?,
            min: e.scalar("min", &DOUBLE)?,
            max: e.scalar("max", &DOUBLE)?,
            nominal: e.scalar("nominal", &DOUBLE)?,
            unbounded: e.scalar("unbounded", &BOOL)?,
        })
    }

    /// `tag` with these attributes appended, in the schema's order.
    pub(crate) fn write(&self, tag: Tag) -> Tag {
        tag.opt("quantity", self.quantity.as_deref())
            .opt("unit", self.unit.as_deref())
            .opt("displayUnit", self.display_unit.as_deref())
            .show("relativeQuantity", self.relative_quantity)
            .double("min", self.min)
            .double("max", self.max)
            .double("nominal", self.nominal)
            .show("unbounded", self.unbounded)
    }
}

impl IntegerAttributes {
    pub(crate) fn read(e: &Element) -> Result<IntegerAttributes, Error> {
        Ok(IntegerAttributes { quantity: e.string("quantity"), min: e.scalar("min", &INT)?, max: e.scalar("max", &INT)? })
    }

    /// `tag` with these attributes appended, in the schema's order.
    pub(crate) fn write(&self, tag: Tag) -> Tag {
        tag.opt("quantity", self.quantity.as_deref()).show("min", self.min).show("max", self.max)
    }
}
