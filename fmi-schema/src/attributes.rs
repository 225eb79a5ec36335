//! The attribute groups a type element shares between a `<SimpleType>` and a
//! variable, declared once with their reader and writer: `fmi2RealAttributes`
//! and `fmi2IntegerAttributes` of `fmi2AttributeGroups.xsd` (FMI 2.0.4
//! section 2.2.3). FMI 3.0 has the same real group (`fmi3RealBaseAttributes`
//! and `fmi3Float64Attributes` of its `Float32`/`Float64`), which
//! [`crate::fmi3`] reads and writes with [`RealAttributes`], and the same
//! integer group but with `min`/`max` in each type's own range:
//! [`IntegerAttributes`] is generic over the value type (`i32` for FMI 2.0,
//! `i128`, holding every type from `Int8` to `UInt64`, for FMI 3.0), and each
//! version passes the reader of its values.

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
/// a variable, of an `<Enumeration>`); `T` is the value type (FMI 2.0 `i32`,
/// FMI 3.0 `i128`: `fmi3::IntegerAttributes`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct IntegerAttributes<T = i32> {
    /// `quantity`.
    pub quantity: Option<String>,
    /// `min`.
    pub min: Option<T>,
    /// `max`.
    pub max: Option<T>,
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

impl IntegerAttributes<i32> {
    pub(crate) fn read(e: &Element) -> Result<IntegerAttributes, Error> {
        IntegerAttributes::read_with(e, |name| e.scalar(name, &INT))
    }
}

impl<T: std::fmt::Display> IntegerAttributes<T> {
    /// The attributes of `e`, `min` and `max` read with `value`.
    pub(crate) fn read_with(e: &Element, value: impl Fn(&'static str) -> Result<Option<T>, Error>) -> Result<Self, Error> {
        Ok(IntegerAttributes { quantity: e.string("quantity"), min: value("min")?, max: value("max")? })
    }

    /// `tag` with these attributes appended, in the schema's order.
    pub(crate) fn write(&self, tag: Tag) -> Tag {
        tag.opt("quantity", self.quantity.as_deref()).show("min", self.min.as_ref()).show("max", self.max.as_ref())
    }
}
