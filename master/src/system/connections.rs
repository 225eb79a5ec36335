//! The connections checked against the units' descriptions: a connection
//! between whole FMI 3.0 arrays expanded into one per element, both ends
//! found, from an output to an input, of connectable types ([`connectable`])
//! and equal declared units, one source per input; and every unconnected
//! input given a start value.
//!
//! Must never: load, instantiate or call an FMU, or change a unit's plan:
//! these are checks on the scenario and the descriptions that return what they
//! resolved (`build` adds the inputs and the outputs they read).

use super::{a_an, UnitIndex, UnitPlan};
use crate::fmi::md::{Causality, VarRef, VarType};
use crate::fmi::Variable;
use crate::scenario::{ConnectionDecl, Origin, Scenario, ScenarioError};
use std::collections::HashMap;

/// The connected inputs: where the connection feeding each is written, keyed
/// by (unit, value reference, type). FMI 2.0 numbers each base type on its
/// own, so an Integer and a Real input may share a number.
pub(super) type FedInputs = HashMap<(usize, VarRef, VarType), Origin>;

/// A connection with both ends found in the units' descriptions and checked.
pub(super) struct ResolvedConnection<'a> {
    /// The connection as declared (after array expansion).
    pub decl: &'a ConnectionDecl,
    /// The source unit's index.
    pub from_unit: usize,
    /// The source output, as its unit's description declares it.
    pub from: Variable,
    /// The receiving unit's index.
    pub to_unit: usize,
    /// The receiving input, as its unit's description declares it.
    pub to: Variable,
}

/// The connections of the scenario, with one between whole FMI 3.0 arrays of
/// the same shape replaced by one per element (in element order). Errors: an
/// array connected to an array of another shape, or to a scalar. An end whose
/// unit or variable does not exist passes unchanged ([`resolve_connections`]
/// names it).
pub(super) fn expand_arrays(declared: &[ConnectionDecl], units: &[UnitPlan], index: &UnitIndex) -> Result<Vec<ConnectionDecl>, ScenarioError> {
    let mut connections = Vec::with_capacity(declared.len());
    for c in declared {
        let array = |(inst, var): &(String, String)| {
            let ui = *index.get(inst.as_str())?;
            let md = &units[ui].fmu.md;
            md.find(var).is_none().then(|| md.array(var)).flatten().map(|a| {
                (a.shape.clone(), a.elements.iter().map(|&i| md.variables[i].name.clone()).collect::<Vec<_>>())
            })
        };
        match (array(&c.from), array(&c.to)) {
            (None, None) => connections.push(c.clone()),
            (Some((fs, fe)), Some((ts, te))) if fs == ts => {
                for (f, t) in fe.into_iter().zip(te) {
                    connections.push(ConnectionDecl { from: (c.from.0.clone(), f), to: (c.to.0.clone(), t), origin: c.origin.clone() });
                }
            }
            (Some((fs, _)), Some((ts, _))) => {
                return Err(c.origin.error(format!(
                    "`{}.{}` is an array of shape {fs:?} but `{}.{}` has shape {ts:?}; whole arrays connect only at the same shape (or connect elements, `{}.{}[1]`)",
                    c.from.0, c.from.1, c.to.0, c.to.1, c.from.0, c.from.1
                )))
            }
            (Some((fs, _)), None) | (None, Some((fs, _))) => {
                let (a, b) = if array(&c.from).is_some() { (&c.from, &c.to) } else { (&c.to, &c.from) };
                return Err(c.origin.error(format!(
                    "`{}.{}` is an array of shape {fs:?} and `{}.{}` is not; connect one element (`{}.{}[1]`) or two arrays of the same shape",
                    a.0, a.1, b.0, b.1, a.0, a.1
                )));
            }
        }
    }
    Ok(connections)
}

/// Resolve and type-check the connections, in order: both ends found, an
/// output to an input, connectable types, equal declared units, one source
/// per input. The first broken rule is the error, at the connection's line.
pub(super) fn resolve_connections<'a>(
    connections: &'a [ConnectionDecl],
    units: &[UnitPlan],
    index: &UnitIndex,
) -> Result<(Vec<ResolvedConnection<'a>>, FedInputs), ScenarioError> {
    let mut resolved = Vec::with_capacity(connections.len());
    let mut fed = FedInputs::new();
    for c in connections {
        let here = &c.origin;
        let find = |(inst, var): &(String, String)| -> Result<(usize, Variable), ScenarioError> {
            let &ui = index.get(inst.as_str()).ok_or_else(|| here.error(format!("connection names unit `{inst}`, which the scenario does not declare")))?;
            let v = units[ui]
                .fmu
                .md
                .find(var)
                .ok_or_else(|| here.error(format!("unit `{inst}` ({}) has no variable `{var}`{}", units[ui].fmu.label(), units[ui].fmu.md.why_missing(var))))?;
            Ok((ui, v.clone()))
        };
        let (fu, fv) = find(&c.from)?;
        let (tu, tv) = find(&c.to)?;
        let fname = format!("{}.{}", c.from.0, c.from.1);
        let tname = format!("{}.{}", c.to.0, c.to.1);
        if fv.causality != Causality::Output {
            return Err(here.error(format!(
                "`{fname}` is {}, not an output; connections go from an output",
                a_an(fv.causality)
            )));
        }
        if tv.causality != Causality::Input {
            return Err(here.error(format!(
                "`{tname}` is {}, not an input; connections go to an input",
                a_an(tv.causality)
            )));
        }
        connectable(&fv, &fname, &tv, &tname).map_err(|m| here.error(m))?;
        if let (Some(a), Some(b)) = (&fv.unit, &tv.unit) {
            if a != b {
                return Err(here.error(format!("unit mismatch: `{fname}` is in {a} but `{tname}` is in {b}")));
            }
        }
        if let Some(prev) = fed.insert((tu, tv.var_ref(), tv.var_type), c.origin.clone()) {
            return Err(here.error(format!("input `{tname}` already has a source (connection at {}); an input takes one source", prev.line_text())));
        }
        resolved.push(ResolvedConnection { decl: c, from_unit: fu, from: fv, to_unit: tu, to: tv });
    }
    Ok((resolved, fed))
}

/// The unconnected-input check: every input of every unit that is neither
/// connected (`fed`) nor set has a start value. The error is at the unit's line.
pub(super) fn check_unconnected_inputs(scenario: &Scenario, units: &[UnitPlan], fed: &FedInputs) -> Result<(), ScenarioError> {
    for (ui, p) in units.iter().enumerate() {
        for v in p.fmu.md.variables.iter().filter(|v| v.causality == Causality::Input) {
            let connected = fed.contains_key(&(ui, v.var_ref(), v.var_type));
            let set = p.settings.iter().any(|(_, name, _)| *name == v.name);
            if !connected && !set && v.start.is_none() {
                return Err(scenario.units[ui].origin.error(format!(
                    "input `{}.{}` ({}) is not connected and has no start value",
                    p.name,
                    v.name,
                    p.fmu.source.display()
                )));
            }
        }
    }
    Ok(())
}

/// Whether output `from` (named `fname`) may feed input `to` (`tname`): the
/// same type, and for an Enumeration the same enumeration type (name and
/// items); or a widening that loses nothing: an integer into an integer type
/// holding its whole range (`Int8`..`Int32` -> `Int64`, `UInt8`..`UInt32` ->
/// `UInt64`, `UInt32` -> `Int64`, `Int8` -> `Int16`, ...), `Float32` ->
/// `Float64`, and an Enumeration into an integer type holding every item (in
/// FMI 2.0 an Enumeration output may feed an Integer input: both are
/// `fmi2Integer`), not the other way round (an integer may be no item of the
/// type). Integers never feed Reals (a user who wants a conversion says so in a
/// unit of its own). Reals must have equal declared units (checked by the
/// caller). Errors name both variables and their types.
fn connectable(from: &Variable, fname: &str, to: &Variable, tname: &str) -> Result<(), String> {
    use crate::fmi::md::Type;
    let enum_type = |v: &Variable| {
        let items: Vec<String> = v.items.iter().map(|(n, x)| format!("{n}={x}")).collect();
        format!("Enumeration `{}` ({})", v.declared_type.as_deref().unwrap_or("?"), items.join(", "))
    };
    let (a, b) = (from.ty(), to.ty());
    // Integer types (not Enumerations) hold ranges; a widening holds the source's.
    let range = |t: Type| t.integer_range().filter(|_| t != Type::Enumeration);
    match (a, b) {
        (Type::Enumeration, Type::Enumeration) => {
            if from.declared_type == to.declared_type && from.items == to.items {
                Ok(())
            } else {
                Err(format!(
                    "enumeration type mismatch: `{fname}` is {} but `{tname}` is {}; an Enumeration connects to an Enumeration of the same type",
                    enum_type(from),
                    enum_type(to)
                ))
            }
        }
        (Type::Enumeration, t) if range(t).is_some_and(|(lo, hi)| from.items.iter().all(|&(_, x)| (lo..=hi).contains(&i128::from(x)))) => Ok(()),
        (t, Type::Enumeration) if range(t).is_some() => Err(format!(
            "type mismatch: `{fname}` is {} but `{tname}` is {}: an integer may take values that are no item; connect an Enumeration of that type (an Enumeration output may feed an integer input, not the reverse)",
            from.type_name(),
            enum_type(to)
        )),
        (a, b) if a == b => Ok(()),
        (Type::Float32, Type::Float64) => Ok(()),
        (a, b) if range(a).zip(range(b)).is_some_and(|((lo, hi), (tlo, thi))| tlo <= lo && hi <= thi) => Ok(()),
        _ => Err(format!(
            "type mismatch: `{fname}` is {} but `{tname}` is {}; a connection joins two variables of the same type, or widens one without loss (an integer into an integer type holding its range, e.g. Int32 -> Int64 or UInt32 -> UInt64; Float32 -> Float64; Enumeration -> Integer)",
            from.type_name(),
            to.type_name()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::connectable;
    use crate::fmi::md::{Type, VarType};
    use crate::system::test_variables::{enumeration, fmi3, variable};

    fn joins(from: &crate::fmi::Variable, to: &crate::fmi::Variable) -> Result<(), String> {
        connectable(from, "a.y", to, "b.u")
    }

    #[test]
    fn integers_widen_only_into_a_type_holding_their_whole_range() {
        // FMI 3.0 section 2.4.7.1 ranges: Int8 [-128, 127], UInt8 [0, 255], ...
        // A widening holds the source's range: lo_to <= lo_from and hi_from <= hi_to.
        let t = |a: Type, b: Type| joins(&fmi3("y", a), &fmi3("u", b));
        for (a, b) in [(Type::Int8, Type::Int16), (Type::UInt8, Type::UInt16), (Type::UInt8, Type::Int16), (Type::UInt32, Type::Int64), (Type::Int32, Type::Int64), (Type::UInt32, Type::UInt64), (Type::Float32, Type::Float64), (Type::Int16, Type::Int16)] {
            assert_eq!(t(a, b), Ok(()), "{a:?} -> {b:?}");
        }
        // Narrowings and sign changes lose values; floats never take integers.
        for (a, b) in [(Type::Int16, Type::Int8), (Type::Int32, Type::UInt64), (Type::UInt64, Type::Int64), (Type::Int8, Type::UInt8), (Type::Float64, Type::Float32), (Type::Int32, Type::Float64), (Type::Boolean, Type::Int32)] {
            let e = t(a, b).expect_err(&format!("{a:?} -> {b:?} accepted"));
            assert!(e.starts_with(&format!("type mismatch: `a.y` is {} but `b.u` is {}", a.as_str(), b.as_str())), "{e}");
        }
        // FMI 2.0 Real and Integer are not the same type.
        assert!(joins(&variable("y", VarType::Integer, None), &variable("u", VarType::Real, None)).is_err());
        assert_eq!(joins(&variable("y", VarType::Integer, None), &variable("u", VarType::Integer, None)), Ok(()));
    }

    #[test]
    fn an_enumeration_feeds_its_own_type_or_an_integer_holding_its_items() {
        let gear = enumeration("y", "Gear", &[("low", 1), ("high", 2)]);
        assert_eq!(joins(&gear, &enumeration("u", "Gear", &[("low", 1), ("high", 2)])), Ok(()));
        // Same name, other items; other name, same items: both refused.
        for other in [enumeration("u", "Gear", &[("low", 1), ("high", 3)]), enumeration("u", "Speed", &[("low", 1), ("high", 2)])] {
            let e = joins(&gear, &other).unwrap_err();
            assert!(e.starts_with("enumeration type mismatch: `a.y` is Enumeration `Gear` (low=1, high=2) but `b.u` is Enumeration"), "{e}");
        }
        // Into an integer: when every item fits (FMI 2.0 Integer, FMI 3.0 Int8), not
        // when one does not (300 > 127), never into a Real.
        assert_eq!(joins(&gear, &variable("u", VarType::Integer, None)), Ok(()));
        assert_eq!(joins(&gear, &fmi3("u", Type::Int8)), Ok(()));
        let wide = enumeration("y", "Wide", &[("a", -128), ("b", 300)]);
        assert!(joins(&wide, &fmi3("u", Type::Int8)).unwrap_err().starts_with("type mismatch: `a.y` is Enumeration but `b.u` is Int8"));
        assert_eq!(joins(&wide, &fmi3("u", Type::Int16)), Ok(()));
        let neg = enumeration("y", "Neg", &[("a", -1)]);
        assert!(joins(&neg, &fmi3("u", Type::UInt8)).is_err(), "-1 is no UInt8");
        assert!(joins(&gear, &variable("u", VarType::Real, None)).is_err());
        // An integer into an Enumeration: refused (it may take values that are no item).
        let e = joins(&variable("y", VarType::Integer, None), &enumeration("u", "Gear", &[("low", 1)])).unwrap_err();
        assert!(e.contains("an integer may take values that are no item"), "{e}");
        assert!(joins(&variable("y", VarType::Real, None), &enumeration("u", "Gear", &[("low", 1)])).unwrap_err().starts_with("type mismatch: `a.y` is Real but"));
    }
}
