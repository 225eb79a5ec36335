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
use crate::fmi::md::{Causality, VarType, Variability};
use crate::fmi::Fmu;
use crate::scenario::{ScenarioError, Setting, UnitDecl};
use std::path::Path;

/// Resolve and check the settings of unit `u` (whose FMU is `fmu`; `dir` the
/// scenario's folder, for file names) in the order written: value reference,
/// variable name and typed value of each. The first bad setting is the error,
/// at its line.
pub(super) fn resolve_settings(u: &UnitDecl, fmu: &Fmu, dir: &Path) -> Result<Vec<(u32, String, Value)>, ScenarioError> {
    u.settings.iter().map(|s| resolve_setting(u, s, fmu, dir)).collect()
}

/// One setting `s` of unit `u`, as [`resolve_settings`] resolves it.
fn resolve_setting(u: &UnitDecl, s: &Setting, fmu: &Fmu, dir: &Path) -> Result<(u32, String, Value), ScenarioError> {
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
    Ok((v.vr, s.variable.clone(), value))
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
