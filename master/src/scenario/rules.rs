//! The rules a scenario's keys must keep, one function each, run in the order
//! of [`RULES`] by [`ScenarioBuilder::build`] whoever made the keys (a TOML
//! file, an SSP system, code). Each error names where the broken key was
//! written ([`Origin`]). Checks against the FMUs are [`crate::system`]'s.
//!
//! Must never: change a key (the builder assembles), or touch an FMU.

use super::{split_name, AlgorithmConfig, Hosting, Origin, ScenarioBuilder, ScenarioError};

/// A rule: `Ok` or the error naming the key that breaks it.
pub(crate) type Rule = fn(&ScenarioBuilder) -> Result<(), ScenarioError>;

/// Every rule with its name, in the order they are checked (the order the
/// sections and keys of a file are read in).
pub(crate) const RULES: &[(&str, Rule)] = &[
    ("simulation times are positive", simulation_times_are_positive),
    ("cycle keys together", cycle_keys_together),
    ("settling needs cycles", settling_needs_cycles),
    ("stop after start", stop_after_start),
    ("settle cycles not negative", settle_cycles_not_negative),
    ("adaptive settling complete", adaptive_settling_complete),
    ("energy criterion complete", energy_criterion_complete),
    ("stop time or cycles", stop_time_or_cycles),
    ("extrapolation order", extrapolation_order),
    ("steps positive and ordered", steps_positive_and_ordered),
    ("threads at least one", threads_at_least_one),
    ("initialization limits", initialization_limits),
    ("error control settings", error_control_settings),
    ("atol_for patterns", atol_for_patterns),
    ("error control keys need rtol", error_control_keys_need_rtol),
    ("unit names valid and unique", unit_names_valid_and_unique),
    ("unit timeouts", unit_timeouts),
    ("unit solver tolerances", unit_solver_tolerances),
    ("at least one unit", at_least_one_unit),
    ("settings named once", settings_named_once),
    ("connection ends are instance.variable", connection_ends_are_instance_variable),
    ("output interval positive", output_interval_positive),
    ("engine names", engine_names),
];

/// Run every rule in order; the first broken one is the error.
pub(crate) fn check(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    RULES.iter().try_for_each(|(_, rule)| rule(b))
}

/// Where section `key` was written (the scenario's file when it was not).
fn section(b: &ScenarioBuilder, key: &str) -> Origin {
    b.origins.get(key).cloned().unwrap_or_else(|| Origin::at(&b.file, None))
}

/// `key = x` is a positive finite number (or not given).
fn positive(x: Option<f64>, key: &str, at: &Origin) -> Result<(), ScenarioError> {
    match x {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(at.error(format!("`{key}` must be a positive number, got {v}"))),
        _ => Ok(()),
    }
}

/// Each of `names` (the key `key`) split as `instance.variable`.
fn pairs(names: &[String], key: &str, at: &Origin) -> Result<(), ScenarioError> {
    match names.iter().find(|n| split_name(n).is_none()) {
        Some(n) => Err(at.error(format!("{key}: `{n}` is not `instance.variable`"))),
        None => Ok(()),
    }
}

fn simulation_times_are_positive(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let at = section(b, "simulation");
    positive(b.simulation.stop_time, "stop_time", &at)?;
    positive(b.simulation.cycles, "cycles", &at)
}

/// `cycle_variable` and `cycle_period`: both or neither, and both when
/// `cycles` is given; the variable `instance.variable`, the period positive.
fn cycle_keys_together(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    const HINT: &str = "e.g. `cycle_variable = \"crank.theta\"` with `cycle_period = \"4pi\"` for a four-stroke engine, or `\"2pi\"` for one revolution";
    let sim = &b.simulation;
    let at = section(b, "simulation");
    let (var, period) = match (&sim.cycle_variable, &sim.cycle_period) {
        (None, None) if sim.cycles.is_none() => return Ok(()),
        (None, None) => return Err(at.error(format!("`cycles` needs `cycle_variable` (the growing output that counts cycles) and `cycle_period` (how much it grows per cycle): {HINT}"))),
        (None, Some(_)) => return Err(at.error(format!("`cycle_period` needs `cycle_variable`: {HINT}"))),
        (Some(v), None) => return Err(at.error(format!("`cycle_variable = \"{v}\"` needs `cycle_period` (how much it grows per cycle; no period is assumed): {HINT}"))),
        (Some(v), Some(p)) => (v, p),
    };
    if split_name(var).is_none() {
        return Err(at.error(format!("cycle_variable `{var}` is not `instance.variable`")));
    }
    let value = period.value();
    if !(value.is_finite() && value > 0.0) {
        return Err(section(b, "cycle_period").error(format!("cycle_period must be positive, got {value}")));
    }
    Ok(())
}

/// Without `cycles`, no settling key.
fn settling_needs_cycles(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let sim = &b.simulation;
    let settling = sim.settle_cycles.is_some() || sim.settle_tolerance.is_some() || sim.settle_energy.is_some() || sim.settle_signals.is_some() || sim.max_settle_cycles.is_some();
    if sim.cycles.is_none() && sim.stop_time.is_some() && settling {
        return Err(section(b, "simulation").error("`settle_cycles`/`settle_tolerance`/`settle_signals`/`max_settle_cycles` need `cycles`"));
    }
    Ok(())
}

/// A stop time without `cycles` is after the start time.
fn stop_after_start(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let (start, sim) = (b.simulation.start_time.unwrap_or(0.0), &b.simulation);
    match (sim.stop_time, sim.cycles) {
        (Some(t), None) if t <= start => Err(section(b, "simulation").error(format!("stop_time {t} is not after start_time {start}"))),
        _ => Ok(()),
    }
}

fn settle_cycles_not_negative(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let settle = b.simulation.settle_cycles.unwrap_or(0.0);
    if b.simulation.cycles.is_some() && !(settle.is_finite() && settle >= 0.0) {
        return Err(section(b, "simulation").error(format!("settle_cycles must be >= 0, got {settle}")));
    }
    Ok(())
}

/// With `cycles`: adaptive settling has a tolerance > 0, signals that are
/// `instance.variable`, and room for at least `max(settle_cycles, 2)` cycles;
/// or none of its keys.
fn adaptive_settling_complete(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let sim = &b.simulation;
    if sim.cycles.is_none() {
        return Ok(());
    }
    let at = section(b, "simulation");
    match (sim.settle_tolerance, &sim.settle_signals) {
        (None, None) if sim.max_settle_cycles.is_none() && sim.settle_energy.is_none() && sim.settle_energy_tolerance.is_none() => Ok(()),
        (Some(tol), Some(names)) if tol > 0.0 && tol.is_finite() && !names.is_empty() => {
            pairs(names, "settle_signals", &at)?;
            let settle = sim.settle_cycles.unwrap_or(0.0);
            let max_cycles = sim.max_settle_cycles.unwrap_or(10);
            if (max_cycles as f64) < settle.max(2.0) {
                return Err(at.error(format!("max_settle_cycles = {max_cycles} is below the minimum of max(settle_cycles, 2) = {}", settle.max(2.0))));
            }
            Ok(())
        }
        _ => Err(at.error("adaptive settling needs `settle_tolerance` > 0 and a non-empty `settle_signals` list (and optionally `max_settle_cycles`, `settle_energy`)")),
    }
}

/// The energy criterion of adaptive settling: two outputs, a tolerance in (0, 1).
fn energy_criterion_complete(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let sim = &b.simulation;
    if sim.cycles.is_none() || sim.settle_tolerance.is_none() || sim.settle_signals.is_none() {
        return Ok(());
    }
    let at = section(b, "simulation");
    match (&sim.settle_energy, sim.settle_energy_tolerance) {
        (None, None) => Ok(()),
        (Some(names), tol) => {
            pairs(names, "settle_energy", &at)?;
            if names.len() != 2 {
                return Err(at.error(format!("settle_energy takes two outputs, [kinetic energy, cumulative work], got {}", names.len())));
            }
            let tolerance = tol.unwrap_or(1e-3);
            if !(tolerance > 0.0 && tolerance < 1.0) {
                return Err(at.error(format!("settle_energy_tolerance must lie in (0, 1), got {tolerance}")));
            }
            Ok(())
        }
        (None, Some(_)) => Err(at.error("settle_energy_tolerance needs settle_energy = [\"unit.kinetic_energy\", \"unit.work\"]")),
    }
}

fn stop_time_or_cycles(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    match (b.simulation.stop_time, b.simulation.cycles) {
        (None, None) => Err(section(b, "simulation").error("[simulation] needs `stop_time` or `cycles`")),
        _ => Ok(()),
    }
}

fn extrapolation_order(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    match b.algorithm.extrapolation {
        Some(e) if !(0..=2).contains(&e) => Err(section(b, "algorithm").error(format!("extrapolation order {e}: expected 0, 1 or 2"))),
        _ => Ok(()),
    }
}

fn steps_positive_and_ordered(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let (a, at) = (&b.algorithm, section(b, "algorithm"));
    positive(a.step, "step", &at)?;
    positive(a.min_step, "min_step", &at)?;
    positive(a.max_step, "max_step", &at)?;
    let d = AlgorithmConfig::default();
    let (min, max) = (a.min_step.unwrap_or(d.min_step), a.max_step.unwrap_or(d.max_step));
    if min > max {
        return Err(at.error(format!("min_step {min} > max_step {max}")));
    }
    Ok(())
}

fn threads_at_least_one(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    match b.algorithm.threads {
        Some(t) if t < 1 => Err(section(b, "algorithm").error(format!("threads must be >= 1, got {t}"))),
        _ => Ok(()),
    }
}

/// The fixed point of algebraic loops: a positive tolerance, at least one iteration.
fn initialization_limits(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let (a, at) = (&b.algorithm, section(b, "algorithm"));
    positive(a.init_tolerance, "init_tolerance", &at)?;
    match a.init_max_iterations {
        Some(n) if n < 1 => Err(at.error(format!("init_max_iterations must be >= 1, got {n}"))),
        _ => Ok(()),
    }
}

/// With `rtol`: positive tolerances and step-size law factors that shrink a
/// rejected step and grow an accepted one.
fn error_control_settings(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let (a, at) = (&b.algorithm, section(b, "algorithm"));
    positive(a.rtol, "rtol", &at)?;
    let Some(rtol) = a.rtol else { return Ok(()) };
    let atol = a.atol.unwrap_or(rtol * 1e-3);
    if !(atol.is_finite() && atol >= 0.0) {
        return Err(at.error(format!("atol must be >= 0, got {atol}")));
    }
    positive(a.safety, "safety", &at)?;
    positive(a.max_growth, "max_growth", &at)?;
    positive(a.max_shrink, "max_shrink", &at)?;
    if a.safety.unwrap_or(0.9) >= 1.0 || a.max_growth.unwrap_or(2.0) <= 1.0 || a.max_shrink.unwrap_or(0.2) >= 1.0 {
        return Err(at.error("need safety < 1, max_growth > 1, max_shrink < 1"));
    }
    positive(a.jump_resolution, "jump_resolution", &at)
}

/// With `rtol`: each `atol_for` pattern names `instance.variable`, with an atol >= 0.
fn atol_for_patterns(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    if b.algorithm.rtol.is_none() {
        return Ok(());
    }
    match b.algorithm.atol_for.iter().find(|(k, v)| !(v.is_finite() && **v >= 0.0 && k.contains('.'))) {
        Some((k, v)) => Err(section(b, "algorithm").error(format!("atol_for: `{k}` = {v}: expected \"instance.variable\" (wildcards allowed) = atol >= 0"))),
        None => Ok(()),
    }
}

/// Without `rtol` (fixed step) no key of error control.
fn error_control_keys_need_rtol(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let a = &b.algorithm;
    let any = a.atol.is_some() || !a.atol_for.is_empty() || a.safety.is_some() || a.max_growth.is_some() || a.max_shrink.is_some() || a.on_jump.is_some() || a.jump_resolution.is_some();
    if a.rtol.is_none() && any {
        return Err(section(b, "algorithm").error("`atol`, `safety`, `max_growth`, `max_shrink`, `on_jump`, `jump_resolution` need `rtol` (error control)"));
    }
    Ok(())
}

/// Unit names are non-empty, without `.`, and unique.
fn unit_names_valid_and_unique(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let mut seen = std::collections::HashSet::new();
    for u in &b.units {
        if u.name.is_empty() || u.name.contains('.') {
            return Err(u.origin.error(format!("unit name `{}` must be non-empty and contain no `.`", u.name)));
        }
        if !seen.insert(u.name.as_str()) {
            return Err(u.origin.error(format!("unit name `{}` is used twice", u.name)));
        }
    }
    Ok(())
}

fn unit_timeouts(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    for u in &b.units {
        if let Hosting::Isolated { timeout_s: Some(t) } = u.hosting {
            if !(t.is_finite() && t > 0.0 && t <= 1e6) {
                return Err(u.origin.error(format!("unit `{}`: timeout_s = {t} must be a positive number of seconds (at most 1e6)", u.name)));
            }
        }
    }
    Ok(())
}

/// A model-exchange unit's `rtol` and `atol` lie in (0, 1).
fn unit_solver_tolerances(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    for u in &b.units {
        let Some(o) = u.interface.me_options() else { continue };
        for (key, v) in [("rtol", o.rtol), ("atol", o.atol)] {
            if let Some(x) = v.filter(|x| !(x.is_finite() && *x > 0.0 && *x < 1.0)) {
                return Err(u.origin.error(format!("unit `{}`: {key} = {x} must be a number in (0, 1)", u.name)));
            }
        }
    }
    Ok(())
}

fn at_least_one_unit(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    match b.units.is_empty() {
        true => Err(Origin::at(&b.file, None).error("the scenario declares no [[unit]]")),
        false => Ok(()),
    }
}

/// A unit's settings name each variable once (a TOML table cannot say one
/// twice; an SSP system can bind one twice, code can push one twice).
fn settings_named_once(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    for u in &b.units {
        for (k, s) in u.settings.iter().enumerate() {
            if let Some(first) = u.settings[..k].iter().find(|f| f.variable == s.variable) {
                return Err(s.origin.error(format!("unit `{}`: `{}` is set twice (also at {})", u.name, s.variable, first.origin)));
            }
        }
    }
    Ok(())
}

fn connection_ends_are_instance_variable(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    for c in &b.connections {
        for (key, end) in [("from", &c.from), ("to", &c.to)] {
            if split_name(end).is_none() {
                return Err(c.origin.error(format!("`{key} = \"{end}\"` is not `instance.variable`")));
            }
        }
    }
    Ok(())
}

fn output_interval_positive(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    positive(b.output.interval, "interval", &section(b, "output"))
}

/// `[engine]`: `crank` an instance name, `power_loss` `instance.variable`
/// patterns, and at least one of them.
fn engine_names(b: &ScenarioBuilder) -> Result<(), ScenarioError> {
    let Some(e) = &b.engine else { return Ok(()) };
    if let Some(c) = e.crank.as_deref().filter(|c| c.is_empty() || c.contains('.')) {
        return Err(e.origin.error(format!("[engine] crank = \"{c}\" is not an instance name (the crank-train unit, e.g. \"crank\")")));
    }
    if let Some(p) = e.power_loss.iter().find(|p| split_name(p).is_none()) {
        return Err(e.origin.error(format!("[engine] power_loss: `{p}` is not `instance.variable` (wildcards allowed, e.g. \"*.power_loss\")")));
    }
    if e.crank.is_none() && e.power_loss.is_empty() {
        return Err(e.origin.error("[engine] names neither `crank` (the crank-train instance the engine report reads) nor `power_loss` (the friction power outputs): remove the table or give one"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{AlgorithmKeys, Interface, MeOptions, OutputKeys, Scenario, Setting, SimulationKeys, UnitDecl};

    /// A scenario every rule accepts: one unit fed by itself, 1 s.
    fn valid() -> ScenarioBuilder {
        Scenario::builder("dir").stop_time(1.0).unit(UnitDecl::new("a", "a.fmu")).connect("a.y", "a.u")
    }

    fn cycles() -> ScenarioBuilder {
        valid().simulation(SimulationKeys { cycles: Some(2.0), cycle_variable: Some("a.y".into()), cycle_period: Some(crate::scenario::CyclePeriod::Pi(4.0)), ..Default::default() })
    }

    fn algorithm(keys: AlgorithmKeys) -> ScenarioBuilder {
        valid().algorithm(keys)
    }

    /// Each rule with a scenario that breaks it (and no other rule before it)
    /// and a piece of its message, the message the TOML reader's tests and
    /// the book give for the same key.
    fn cases() -> Vec<(&'static str, ScenarioBuilder, &'static str)> {
        let sim = |keys: SimulationKeys| valid().simulation(keys);
        let unit = |u: UnitDecl| Scenario::builder("dir").stop_time(1.0).unit(u);
        let mut twice = UnitDecl::new("a", "a.fmu").set("k", 1.0);
        twice.settings.push(Setting { variable: "k".into(), value: toml::Value::Float(2.0), origin: Origin::default() });
        vec![
            ("simulation times are positive", valid().stop_time(-1.0), "`stop_time` must be a positive number, got -1"),
            ("cycle keys together", valid().cycles(2.0, 0.0), "`cycles` needs `cycle_variable`"),
            ("settling needs cycles", sim(SimulationKeys { stop_time: Some(1.0), settle_cycles: Some(1.0), ..Default::default() }), "need `cycles`"),
            ("stop after start", valid().start_time(2.0), "stop_time 1 is not after start_time 2"),
            ("settle cycles not negative", { let mut b = cycles(); b.simulation.settle_cycles = Some(-1.0); b }, "settle_cycles must be >= 0, got -1"),
            ("adaptive settling complete", { let mut b = cycles(); b.simulation.settle_tolerance = Some(1e-3); b }, "adaptive settling needs `settle_tolerance` > 0"),
            ("energy criterion complete", { let mut b = cycles(); b.simulation.settle_tolerance = Some(1e-3); b.simulation.settle_signals = Some(vec!["a.y".into()]); b.simulation.settle_energy = Some(vec!["a.k".into()]); b }, "settle_energy takes two outputs"),
            ("stop time or cycles", sim(SimulationKeys::default()), "[simulation] needs `stop_time` or `cycles`"),
            ("extrapolation order", algorithm(AlgorithmKeys { extrapolation: Some(3), ..Default::default() }), "extrapolation order 3: expected 0, 1 or 2"),
            ("steps positive and ordered", algorithm(AlgorithmKeys { min_step: Some(1.0), max_step: Some(0.5), ..Default::default() }), "min_step 1 > max_step 0.5"),
            ("threads at least one", algorithm(AlgorithmKeys { threads: Some(0), ..Default::default() }), "threads must be >= 1, got 0"),
            ("initialization limits", algorithm(AlgorithmKeys { init_max_iterations: Some(0), ..Default::default() }), "init_max_iterations must be >= 1, got 0"),
            ("error control settings", algorithm(AlgorithmKeys { rtol: Some(1e-3), safety: Some(1.5), ..Default::default() }), "need safety < 1, max_growth > 1, max_shrink < 1"),
            ("atol_for patterns", algorithm(AlgorithmKeys { rtol: Some(1e-3), atol_for: [("nodot".to_string(), 1.0)].into(), ..Default::default() }), "atol_for: `nodot` = 1"),
            ("error control keys need rtol", algorithm(AlgorithmKeys { atol: Some(1e-6), ..Default::default() }), "need `rtol` (error control)"),
            ("unit names valid and unique", valid().unit(UnitDecl::new("a", "b.fmu")), "unit name `a` is used twice"),
            ("unit timeouts", unit(UnitDecl { hosting: Hosting::Isolated { timeout_s: Some(0.0) }, ..UnitDecl::new("a", "a.fmu") }), "timeout_s = 0 must be a positive number of seconds"),
            ("unit solver tolerances", unit(UnitDecl { interface: Interface::ModelExchange(MeOptions { rtol: Some(2.0), ..Default::default() }), ..UnitDecl::new("a", "a.fmu") }), "rtol = 2 must be a number in (0, 1)"),
            ("at least one unit", Scenario::builder("dir").stop_time(1.0), "the scenario declares no [[unit]]"),
            ("settings named once", unit(twice), "unit `a`: `k` is set twice"),
            ("connection ends are instance.variable", valid().connect("ay", "a.u"), "`from = \"ay\"` is not `instance.variable`"),
            ("output interval positive", valid().output(OutputKeys { interval: Some(0.0), ..Default::default() }), "`interval` must be a positive number, got 0"),
            ("engine names", valid().engine(None, Vec::new()), "[engine] names neither `crank`"),
        ]
    }

    #[test]
    fn each_rule_refuses_its_bad_case_with_its_message() {
        assert!(valid().build().is_ok() && cycles().build().is_ok());
        let cases = cases();
        // Every rule has a case, and every case names a rule.
        let mut named: Vec<&str> = cases.iter().map(|c| c.0).collect();
        let mut all: Vec<&str> = RULES.iter().map(|r| r.0).collect();
        named.sort();
        all.sort();
        assert_eq!(named, all);
        for (name, b, needle) in cases {
            let rule = RULES.iter().find(|r| r.0 == name).map(|r| r.1).unwrap_or_else(|| panic!("no rule {name}"));
            let by_rule = rule(&b).expect_err(name);
            assert!(by_rule.message.contains(needle), "{name}: {by_rule}");
            // build() reports the same rule: no rule before it is broken.
            let built = b.build().expect_err(name);
            assert!(built.message.contains(needle), "{name}: {built}");
            // Made in code, the error names the scenario as built in code.
            assert_eq!(built.file, std::path::PathBuf::from(crate::scenario::BUILT_IN_CODE), "{name}: {built}");
        }
    }
}
