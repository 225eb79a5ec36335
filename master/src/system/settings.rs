//! A unit's settings resolved against its FMU's description: each
//! `[unit.parameters]` / `--set` value checked against the variable it names
//! (found, a parameter or input, not a constant, of a compatible type, in the
//! declared range) and turned into the typed [`Value`] the unit is set with;
//! and the unit's interface (co-simulation or model exchange, with its solver
//! settings).
//!
//! Must never: load, instantiate or call an FMU (only its description is
//! read), or change the scenario: these are checks that return what they
//! resolved.

use super::{a_an, Value};
use crate::fmi::md::{Causality, VarRef, VarType, Variability};
use crate::fmi::Fmu;
use crate::scenario::{ScenarioError, Setting, UnitDecl};
use std::path::Path;

/// Resolve and check the settings of unit `u` (whose FMU is `fmu`; `dir` the
/// scenario's folder, for file names) in the order written: value reference,
/// variable name and typed value of each. The first bad setting is the error,
/// at its line.
pub(super) fn resolve_settings(u: &UnitDecl, fmu: &Fmu, dir: &Path) -> Result<Vec<(VarRef, String, Value)>, ScenarioError> {
    u.settings.iter().map(|s| resolve_setting(u, s, fmu, dir)).collect()
}

/// One setting `s` of unit `u`, as [`resolve_settings`] resolves it.
fn resolve_setting(u: &UnitDecl, s: &Setting, fmu: &Fmu, dir: &Path) -> Result<(VarRef, String, Value), ScenarioError> {
    let v = fmu.md.find(&s.variable).ok_or_else(|| {
        s.origin.error(format!(
            "unit `{}` ({}) has no variable `{}`{}",
            u.name,
            fmu.label(),
            s.variable,
            fmu.md.why_missing(&s.variable)
        ))
    })?;
    let bad = |m: String| s.origin.error(m);
    if !matches!(v.causality, Causality::Parameter | Causality::Input) {
        return Err(bad(format!(
            "`{}.{}` is {} and cannot be set (only parameters and inputs)",
            u.name, s.variable, a_an(v.causality)
        )));
    }
    if v.variability == Variability::Constant {
        return Err(bad(format!(
            "`{}.{}` is a constant and cannot be set",
            u.name, s.variable
        )));
    }
    let value = match (v.var_type, &s.value) {
        (VarType::Real, toml::Value::Float(x)) => Value::Real(*x),
        (VarType::Real, toml::Value::Integer(x)) => Value::Real(*x as f64),
        (VarType::Integer | VarType::Enumeration, toml::Value::Integer(x))
            if i32::try_from(*x).is_ok() =>
        {
            Value::Integer(*x as i32)
        }
        (VarType::Enumeration, toml::Value::String(name)) => match v.items.iter().find(|(n, _)| n == name) {
            // An `Enumeration`'s items fit an i32 (crate::fmi::md): else it is carried as Int64.
            Some((_, x)) => match i32::try_from(*x) {
                Ok(x) => Value::Integer(x),
                Err(_) => return Err(bad(enum_value_error(&u.name, v, &format!("`{name}` (= {x}, beyond 32 bits)")))),
            },
            None => return Err(bad(enum_value_error(&u.name, v, &format!("`{name}`")))),
        },
        (VarType::Boolean, toml::Value::Boolean(b)) => Value::Boolean(*b),
        (VarType::String, toml::Value::String(x)) => {
            Value::String(resolve_file_value(dir, x))
        }
        // An FMI 3.0 Enumeration with items beyond 32 bits, set by an item's name.
        (VarType::Int64, toml::Value::String(name)) if v.items.iter().any(|(n, _)| n == name) => {
            Value::Int64(v.items.iter().find(|(n, _)| n == name).map_or(0, |(_, x)| *x))
        }
        (VarType::Int64 | VarType::UInt64 | VarType::Binary, val) => {
            wide_value(v, val).map_err(|why| bad(format!("`{}.{}` is {} but the value `{val}` is not: {why}", u.name, s.variable, v.type_name())))?
        }
        (t, val) => {
            return Err(bad(format!(
                "`{}.{}` is {t} but the value `{val}` is not",
                u.name, s.variable
            )))
        }
    };
    admissible(&u.name, v, &value).map_err(bad)?;
    Ok((v.var_ref(), s.variable.clone(), value))
}

/// A String setting that names a file relative to the scenario's folder
/// `dir` (e.g. a table file) becomes that file's absolute path, so units find
/// it whatever the working directory. Other strings pass unchanged.
fn resolve_file_value(dir: &Path, value: &str) -> String {
    let p = Path::new(value);
    if value.is_empty() || p.is_absolute() {
        return value.to_string();
    }
    let candidate = dir.join(p);
    match candidate.canonicalize() {
        Ok(abs) if abs.is_file() => abs.display().to_string(),
        _ => value.to_string(),
    }
}

/// Whether unit `u` runs the FMU's model-exchange interface, and its solver settings:
/// `kind = "model-exchange"`, or no `kind` and no `<CoSimulation>`.
pub(super) fn model_exchange_settings(u: &UnitDecl, fmu: &Fmu) -> Result<Option<crate::fmi::me::MeSettings>, String> {
    use crate::scenario::Interface;
    let md = &fmu.md;
    let (me, options) = match &u.interface {
        Interface::ModelExchange(o) => {
            if md.model_exchange.is_none() {
                return Err(format!("unit `{}`: kind = \"model-exchange\" but {} has no <ModelExchange> interface", u.name, fmu.label()));
            }
            (true, *o)
        }
        Interface::CoSimulation => {
            if !md.has_co_simulation {
                return Err(format!("unit `{}`: kind = \"co-simulation\" but {} has model exchange only (remove `kind`)", u.name, fmu.label()));
            }
            (false, Default::default())
        }
        Interface::FmuDefault(o) => (!md.has_co_simulation, *o),
    };
    if !me {
        if options.any() {
            return Err(format!(
                "unit `{}`: solver, rtol and atol are settings of a model-exchange unit; {} runs as co-simulation (add kind = \"model-exchange\")",
                u.name,
                fmu.label()
            ));
        }
        return Ok(None);
    }
    if let (true, Some(m)) = (md.has_co_simulation, &md.model_exchange) {
        if m.caps.model_identifier != md.co_simulation.model_identifier {
            return Err(format!(
                "unit `{}`: the model-exchange interface of {} is another library (`{}`) than its co-simulation one (`{}`); this master loads one library per FMU",
                u.name,
                fmu.label(),
                m.caps.model_identifier,
                md.co_simulation.model_identifier
            ));
        }
    }
    Ok(Some(crate::fmi::me::MeSettings {
        method: options.solver.unwrap_or(crate::me::Method::Bdf),
        rtol: options.rtol.unwrap_or(1e-6),
        atol: options.atol.unwrap_or(crate::me::ATOL_PER_RTOL * options.rtol.unwrap_or(1e-6)),
    }))
}

/// A setting of an FMI 3.0 `Int64`, `UInt32`, `UInt64` or `Binary` variable
/// `v`: an integer in the type's range, exactly (as a TOML integer, or as
/// decimal text: a `UInt64` above `i64::MAX` cannot be a TOML integer), or for
/// `Binary` the bytes as hex text (`"0a1b"`; `--set u.b=0a1b`). `Err`: why not.
fn wide_value(v: &crate::fmi::Variable, value: &toml::Value) -> Result<Value, String> {
    let (lo, hi) = v.ty().integer_range().unwrap_or((0, 0));
    let x: i128 = match (v.var_type, value) {
        (VarType::Binary, toml::Value::String(text)) => {
            return crate::fmi::md::unhex(text).map(Value::Binary).ok_or_else(|| "Binary values are hex text, two digits a byte (`\"0a1b\"`)".into())
        }
        (VarType::Binary, _) => return Err("Binary values are hex text in quotes, two digits a byte (`\"0a1b\"`)".into()),
        (_, toml::Value::Integer(x)) => i128::from(*x),
        // Decimal text: beyond i64, which TOML cannot write as an integer.
        (_, toml::Value::String(text)) if text.strip_prefix('-').unwrap_or(text).bytes().all(|c| c.is_ascii_digit()) && !text.trim_start_matches('-').is_empty() => {
            text.parse::<i128>().unwrap_or(i128::MAX)
        }
        _ => return Err(format!("{} values are integers", v.type_name())),
    };
    if x < lo || x > hi {
        return Err(format!("it is outside the range of {}, [{lo}, {hi}]", v.type_name()));
    }
    // In the type's range, so in its carrier's.
    Ok(match v.var_type {
        VarType::UInt64 => Value::UInt64(x as u64),
        _ => Value::Int64(x as i64),
    })
}

/// Whether a setting's `value` of variable `v` (of unit `unit`) is one the
/// model description admits: within the declared `min`/`max` (the variable's,
/// else its declared type's) and, for an Enumeration, one of its items.
fn admissible(unit: &str, v: &crate::fmi::Variable, value: &Value) -> Result<(), String> {
    let x = match value {
        Value::Real(x) => *x,
        Value::Integer(i) => f64::from(*i),
        // Declared bounds of 64-bit integers, compared as f64: exact below
        // 2^53, and within one unit in the last place of the bound beyond.
        Value::Int64(i) => *i as f64,
        Value::UInt64(i) => *i as f64,
        Value::Boolean(_) | Value::String(_) | Value::Binary(_) => return Ok(()),
    };
    // An Enumeration's value is one of its items, compared exactly (FMI 3.0 items are Int64).
    let item = match value {
        Value::Integer(i) => Some(i64::from(*i)),
        Value::Int64(i) => Some(*i),
        _ => None,
    };
    if v.ty() == crate::fmi::md::Type::Enumeration && !v.items.is_empty() && item.is_some_and(|i| v.item_name(i).is_none()) {
        return Err(enum_value_error(unit, v, &item.map_or(x.to_string(), |i| i.to_string())));
    }
    let below = v.min.is_some_and(|lo| x < lo);
    let above = v.max.is_some_and(|hi| x > hi);
    if below || above || x.is_nan() && (v.min.is_some() || v.max.is_some()) {
        let bound = |b: Option<f64>, inf: &str| b.map(|b| b.to_string()).unwrap_or_else(|| inf.to_string());
        return Err(format!(
            "`{unit}.{}` = {x} is outside its declared range [{}, {}] (min/max in the model description)",
            v.name,
            bound(v.min, "-inf"),
            bound(v.max, "inf")
        ));
    }
    Ok(())
}

/// "`unit.var` is an Enumeration of type `T`: VALUE is none of its items (a=1, b=2)".
fn enum_value_error(unit: &str, v: &crate::fmi::Variable, value: &str) -> String {
    let items: Vec<String> = v.items.iter().map(|(n, x)| format!("{n} = {x}")).collect();
    format!(
        "`{unit}.{}` is an Enumeration of type `{}`: {value} is none of its items ({}); give an item's name or value",
        v.name,
        v.declared_type.as_deref().unwrap_or("?"),
        items.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::{admissible, resolve_file_value, wide_value, Value};
    use crate::fmi::md::{Type, VarType};
    use crate::fmi::Variable;
    use crate::system::test_variables::{enumeration, fmi3, variable};

    fn int(x: i64) -> toml::Value {
        toml::Value::Integer(x)
    }
    fn text(s: &str) -> toml::Value {
        toml::Value::String(s.into())
    }

    #[test]
    fn wide_integers_are_taken_exactly_up_to_the_ends_of_their_range() {
        // The ends of the FMI 3.0 ranges are admitted, one beyond refused.
        let (u64v, i64v, u32v) = (fmi3("u", Type::UInt64), fmi3("i", Type::Int64), fmi3("w", Type::UInt32));
        assert_eq!(wide_value(&u64v, &text("18446744073709551615")), Ok(Value::UInt64(u64::MAX)));
        assert_eq!(wide_value(&u64v, &int(0)), Ok(Value::UInt64(0)));
        assert_eq!(wide_value(&u64v, &text("18446744073709551616")), Err("it is outside the range of UInt64, [0, 18446744073709551615]".into()));
        assert_eq!(wide_value(&u64v, &int(-1)), Err("it is outside the range of UInt64, [0, 18446744073709551615]".into()));
        assert_eq!(wide_value(&i64v, &int(i64::MIN)), Ok(Value::Int64(i64::MIN)));
        assert_eq!(wide_value(&i64v, &int(i64::MAX)), Ok(Value::Int64(i64::MAX)));
        assert_eq!(wide_value(&i64v, &text("-5")), Ok(Value::Int64(-5)));
        assert_eq!(wide_value(&u32v, &int(4_294_967_295)), Ok(Value::Int64(4_294_967_295)));
        assert_eq!(wide_value(&u32v, &int(4_294_967_296)), Err("it is outside the range of UInt32, [0, 4294967295]".into()));
        // Not decimal text: a lone sign, nothing, letters, a float.
        for bad in [text("-"), text(""), text("12a"), text("1-2"), toml::Value::Float(1.0)] {
            assert_eq!(wide_value(&i64v, &bad), Err("Int64 values are integers".into()), "{bad}");
        }
    }

    #[test]
    fn binary_values_are_hex_text() {
        let b = fmi3("b", Type::Binary);
        assert_eq!(wide_value(&b, &text("0a1B")), Ok(Value::Binary(vec![0x0a, 0x1b])));
        assert_eq!(wide_value(&b, &text("0a1")), Err("Binary values are hex text, two digits a byte (`\"0a1b\"`)".into()));
        assert_eq!(wide_value(&b, &int(10)), Err("Binary values are hex text in quotes, two digits a byte (`\"0a1b\"`)".into()));
    }

    fn ranged(min: Option<f64>, max: Option<f64>) -> Variable {
        Variable { min, max, ..variable("p", VarType::Real, None) }
    }

    #[test]
    fn a_value_is_admitted_within_its_declared_range_ends_included() {
        let v = ranged(Some(0.0), Some(1.0));
        for x in [0.0, 0.5, 1.0] {
            assert_eq!(admissible("u", &v, &Value::Real(x)), Ok(()), "{x}");
        }
        for x in [-0.5, 1.5, f64::NAN] {
            assert_eq!(
                admissible("u", &v, &Value::Real(x)),
                Err(format!("`u.p` = {x} is outside its declared range [0, 1] (min/max in the model description)")),
                "{x}"
            );
        }
        // One bound: the other shown as infinite; NaN refused with either bound.
        assert_eq!(admissible("u", &ranged(Some(2.0), None), &Value::Real(1.0)), Err("`u.p` = 1 is outside its declared range [2, inf] (min/max in the model description)".into()));
        assert_eq!(admissible("u", &ranged(None, Some(2.0)), &Value::Real(3.0)), Err("`u.p` = 3 is outside its declared range [-inf, 2] (min/max in the model description)".into()));
        assert!(admissible("u", &ranged(None, Some(2.0)), &Value::Real(f64::NAN)).is_err());
        assert!(admissible("u", &ranged(Some(2.0), None), &Value::Real(f64::NAN)).is_err());
        // No bounds: anything, NaN too (nothing declared to compare with).
        assert_eq!(admissible("u", &ranged(None, None), &Value::Real(f64::NAN)), Ok(()));
        // Integers and 64-bit integers are compared the same way.
        let n = Variable { min: Some(-3.0), max: Some(3.0), ..variable("n", VarType::Integer, None) };
        assert_eq!(admissible("u", &n, &Value::Integer(3)), Ok(()));
        assert!(admissible("u", &n, &Value::Integer(4)).is_err());
        assert!(admissible("u", &Variable { min: Some(0.0), max: Some(10.0), ..fmi3("w", Type::Int64) }, &Value::Int64(11)).is_err());
        assert!(admissible("u", &Variable { min: Some(0.0), max: Some(10.0), ..fmi3("w", Type::UInt64) }, &Value::UInt64(11)).is_err());
        assert_eq!(admissible("u", &Variable { min: Some(0.0), max: Some(10.0), ..fmi3("w", Type::UInt64) }, &Value::UInt64(10)), Ok(()));
        // Booleans and texts have no range.
        assert_eq!(admissible("u", &ranged(Some(2.0), Some(3.0)), &Value::Boolean(true)), Ok(()));
    }

    #[test]
    fn an_enumeration_value_must_be_one_of_its_items() {
        let g = enumeration("g", "Gear", &[("low", 1), ("high", 2)]);
        assert_eq!(admissible("u", &g, &Value::Integer(2)), Ok(()));
        assert_eq!(
            admissible("u", &g, &Value::Integer(3)),
            Err("`u.g` is an Enumeration of type `Gear`: 3 is none of its items (low = 1, high = 2); give an item's name or value".into())
        );
        // An FMI 3.0 Enumeration with an item beyond i32 is set as Int64: its
        // value too must be an item, compared exactly.
        let far = Variable { items: vec![("near".into(), 1), ("far".into(), 3_000_000_000)], ..enumeration("g", "Far", &[]) };
        assert_eq!(admissible("u", &far, &Value::Int64(3_000_000_000)), Ok(()));
        assert_eq!(
            admissible("u", &far, &Value::Int64(3_000_000_001)),
            Err("`u.g` is an Enumeration of type `Far`: 3000000001 is none of its items (near = 1, far = 3000000000); give an item's name or value".into())
        );
        // An enumeration whose type lists no items: no item to check against.
        assert_eq!(admissible("u", &enumeration("g", "Open", &[]), &Value::Integer(7)), Ok(()));
        // An Integer is no Enumeration, whatever items it carries.
        let n = Variable { items: vec![("a".into(), 1)], ..variable("n", VarType::Integer, None) };
        assert_eq!(admissible("u", &n, &Value::Integer(5)), Ok(()));
    }

    #[test]
    fn a_file_name_becomes_its_absolute_path_other_texts_stay() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("table.csv"), "1,2\n").unwrap();
        std::fs::create_dir(d.path().join("sub")).unwrap();
        let abs = d.path().join("table.csv").canonicalize().unwrap().display().to_string();
        assert_eq!(resolve_file_value(d.path(), "table.csv"), abs);
        for same in ["", "missing.csv", "sub", "just text", "/no/such/file"] {
            assert_eq!(resolve_file_value(d.path(), same), same);
        }
        // An absolute name stays as written (not canonicalized).
        let written = format!("{}/./table.csv", d.path().display());
        assert_eq!(resolve_file_value(d.path(), &written), written);
    }
}
