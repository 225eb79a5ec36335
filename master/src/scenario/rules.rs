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
    let any = a.atol.is_some() || !a.atol_for.is_empty() || a.safety.is_some() || a.max_growth.is_some() || a.max_shrink.is_some() || a.on_jump.is_some() || a.jump_resolution.is_some() || a.step_law.is_some();
    if a.rtol.is_none() && any {
        return Err(section(b, "algorithm").error("`atol`, `safety`, `max_growth`, `max_shrink`, `on_jump`, `jump_resolution`, `step_law` need `rtol` (error control)"));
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

    /// `b` passes every rule (`Ok`) or breaks one with a message holding `needle`.
    fn verdict(b: ScenarioBuilder) -> Result<(), String> {
        check(&b).map_err(|e| e.message)
    }

    fn refused(b: ScenarioBuilder, needle: &str) {
        match verdict(b) {
            Err(m) => assert!(m.contains(needle), "refused, but with `{m}`, not `{needle}`"),
            Ok(()) => panic!("accepted; expected a refusal with `{needle}`"),
        }
    }

    fn accepted(b: ScenarioBuilder, what: &str) {
        assert_eq!(verdict(b), Ok(()), "{what}");
    }

    /// The rules' edges, each key at the value it may still take and just past
    /// it (the documented ranges of book/src/reference/scenario.md).
    #[test]
    fn positive_keys_take_any_positive_finite_number_only() {
        let sim = |t: f64| valid().stop_time(t);
        accepted(sim(1e-300), "a tiny stop_time is positive");
        for bad in [0.0, f64::INFINITY, f64::NAN] {
            refused(sim(bad), "`stop_time` must be a positive number");
        }
        refused(valid().simulation(SimulationKeys { stop_time: Some(1.0), cycles: Some(0.0), ..Default::default() }), "`cycles` must be a positive number");
        let alg = |k: AlgorithmKeys| verdict(algorithm(k));
        assert!(alg(AlgorithmKeys { step: Some(0.0), ..Default::default() }).unwrap_err().contains("`step` must be a positive"));
        assert!(alg(AlgorithmKeys { min_step: Some(-1.0), ..Default::default() }).unwrap_err().contains("`min_step` must be a positive"));
        assert!(alg(AlgorithmKeys { max_step: Some(f64::NAN), ..Default::default() }).unwrap_err().contains("`max_step` must be a positive"));
        assert!(alg(AlgorithmKeys { init_tolerance: Some(0.0), ..Default::default() }).unwrap_err().contains("`init_tolerance` must be a positive"));
        assert!(alg(AlgorithmKeys { rtol: Some(0.0), ..Default::default() }).unwrap_err().contains("`rtol` must be a positive"));
        refused(valid().output(OutputKeys { interval: Some(-1.0), ..Default::default() }), "`interval` must be a positive");
        accepted(valid().output(OutputKeys { interval: Some(0.5), ..Default::default() }), "interval 0.5");
    }

    #[test]
    fn the_stop_is_after_the_start_and_steps_are_ordered() {
        refused(valid().start_time(1.0), "stop_time 1 is not after start_time 1");
        accepted(valid().start_time(0.5), "stop after start");
        // With cycles the stop time is no end (cycles end the run).
        let mut b = cycles();
        b.simulation.stop_time = Some(1.0);
        b.simulation.start_time = Some(5.0);
        accepted(b, "cycles with an earlier stop_time");
        accepted(algorithm(AlgorithmKeys { min_step: Some(0.5), max_step: Some(0.5), ..Default::default() }), "min_step = max_step");
        // The defaults: min_step 1e-10, max_step infinite.
        accepted(algorithm(AlgorithmKeys { min_step: Some(1e9), ..Default::default() }), "a large min_step under the infinite default max_step");
        refused(algorithm(AlgorithmKeys { max_step: Some(1e-11), ..Default::default() }), "min_step 0.0000000001 > max_step 0.00000000001");
        for (t, ok) in [(1, true), (0, false), (-1, false)] {
            assert_eq!(verdict(algorithm(AlgorithmKeys { threads: Some(t), ..Default::default() })).is_ok(), ok, "threads = {t}");
            assert_eq!(verdict(algorithm(AlgorithmKeys { init_max_iterations: Some(t), ..Default::default() })).is_ok(), ok, "init_max_iterations = {t}");
        }
        for (e, ok) in [(0, true), (2, true), (3, false), (-1, false)] {
            assert_eq!(verdict(algorithm(AlgorithmKeys { extrapolation: Some(e), ..Default::default() })).is_ok(), ok, "extrapolation = {e}");
        }
    }

    #[test]
    fn cycle_keys_come_together_with_a_positive_period() {
        use crate::scenario::CyclePeriod;
        let sim = |keys: SimulationKeys| valid().simulation(keys);
        let var = || Some("a.y".to_string());
        accepted(sim(SimulationKeys { stop_time: Some(1.0), cycle_variable: var(), cycle_period: Some(CyclePeriod::Pi(2.0)), ..Default::default() }), "a cycle variable without cycles (counted, no stop)");
        refused(sim(SimulationKeys { stop_time: Some(1.0), cycle_period: Some(CyclePeriod::Pi(2.0)), ..Default::default() }), "`cycle_period` needs `cycle_variable`");
        refused(sim(SimulationKeys { stop_time: Some(1.0), cycle_variable: var(), ..Default::default() }), "`cycle_variable = \"a.y\"` needs `cycle_period`");
        refused(sim(SimulationKeys { cycles: Some(1.0), cycle_variable: Some("ay".into()), cycle_period: Some(CyclePeriod::Pi(2.0)), ..Default::default() }), "cycle_variable `ay` is not `instance.variable`");
        for p in [0.0, -1.0, f64::INFINITY] {
            refused(sim(SimulationKeys { cycles: Some(1.0), cycle_variable: var(), cycle_period: Some(CyclePeriod::Pi(p)), ..Default::default() }), "cycle_period must be positive");
        }
    }

    #[test]
    fn settling_keys_need_cycles_and_adaptive_settling_its_limits() {
        // Each settling key alone, with a stop time and no cycles: refused.
        let alone: [fn(&mut SimulationKeys); 5] = [
            |s| s.settle_cycles = Some(1.0),
            |s| s.settle_tolerance = Some(1e-3),
            |s| s.settle_energy = Some(vec!["a.k".into(), "a.w".into()]),
            |s| s.settle_signals = Some(vec!["a.y".into()]),
            |s| s.max_settle_cycles = Some(4),
        ];
        for set in alone {
            let mut keys = SimulationKeys { stop_time: Some(1.0), ..Default::default() };
            set(&mut keys);
            refused(valid().simulation(keys), "need `cycles`");
        }
        // With cycles, a stop time beside the settling keys is no contradiction.
        let mut b = cycles();
        b.simulation.stop_time = Some(1.0);
        b.simulation.settle_cycles = Some(1.0);
        accepted(b, "cycles, settle_cycles and a stop time");
        // Without cycles a negative settle_cycles is no error of its own: the
        // missing stop is (settling keys without cycles are refused with a stop time).
        refused(valid().simulation(SimulationKeys { settle_cycles: Some(-1.0), ..Default::default() }), "[simulation] needs `stop_time` or `cycles`");
        // Settle cycles: 0 and more, not negative or NaN.
        let settle = |x: f64| { let mut b = cycles(); b.simulation.settle_cycles = Some(x); b };
        accepted(settle(0.0), "settle_cycles = 0");
        refused(settle(-0.5), "settle_cycles must be >= 0, got -0.5");
        refused(settle(f64::NAN), "settle_cycles must be >= 0, got NaN");
        // Adaptive: a tolerance > 0, signals, max_settle_cycles >= max(settle_cycles, 2).
        let adaptive = |tol: f64, signals: Vec<String>, settle: Option<f64>, max: Option<u32>| {
            let mut b = cycles();
            b.simulation.settle_tolerance = Some(tol);
            b.simulation.settle_signals = Some(signals);
            b.simulation.settle_cycles = settle;
            b.simulation.max_settle_cycles = max;
            b
        };
        let y = || vec!["a.y".to_string()];
        accepted(adaptive(1e-3, y(), None, None), "adaptive settling, defaults");
        accepted(adaptive(1e-3, y(), None, Some(2)), "max_settle_cycles = 2 = max(settle_cycles, 2)");
        refused(adaptive(1e-3, y(), None, Some(1)), "max_settle_cycles = 1 is below the minimum of max(settle_cycles, 2) = 2");
        accepted(adaptive(1e-3, y(), Some(3.5), Some(4)), "max_settle_cycles 4 >= 3.5");
        refused(adaptive(1e-3, y(), Some(3.5), Some(3)), "max_settle_cycles = 3 is below the minimum of max(settle_cycles, 2) = 3.5");
        refused(adaptive(1e-3, y(), Some(12.0), None), "max_settle_cycles = 10 is below");
        for (tol, signals) in [(0.0, y()), (f64::INFINITY, y()), (1e-3, vec![])] {
            refused(adaptive(tol, signals, None, None), "adaptive settling needs `settle_tolerance` > 0");
        }
        refused(adaptive(1e-3, vec!["ay".into()], None, None), "settle_signals: `ay` is not `instance.variable`");
        // A settling key without the tolerance and signals: refused.
        let mut b = cycles();
        b.simulation.max_settle_cycles = Some(5);
        refused(b, "adaptive settling needs");
        let mut b = cycles();
        b.simulation.settle_energy_tolerance = Some(0.1);
        refused(b, "adaptive settling needs");
        // The energy criterion: two outputs, a tolerance in (0, 1) (default 1e-3).
        let energy = |names: Vec<&str>, tol: Option<f64>| {
            let mut b = adaptive(1e-3, y(), None, None);
            b.simulation.settle_energy = (!names.is_empty()).then(|| names.iter().map(|s| s.to_string()).collect());
            b.simulation.settle_energy_tolerance = tol;
            b
        };
        accepted(energy(vec!["a.k", "a.w"], None), "energy, default tolerance");
        accepted(energy(vec!["a.k", "a.w"], Some(0.5)), "energy tolerance 0.5");
        for tol in [0.0, 1.0, f64::NAN] {
            refused(energy(vec!["a.k", "a.w"], Some(tol)), "settle_energy_tolerance must lie in (0, 1)");
        }
        refused(energy(vec!["a.k", "a.w", "a.x"], None), "settle_energy takes two outputs, [kinetic energy, cumulative work], got 3");
        refused(energy(vec!["a.k", "aw"], None), "settle_energy: `aw` is not `instance.variable`");
        refused(energy(vec![], Some(0.1)), "settle_energy_tolerance needs settle_energy");
    }

    #[test]
    fn error_control_has_positive_tolerances_and_a_law_that_shrinks_and_grows() {
        let ec = |k: AlgorithmKeys| algorithm(AlgorithmKeys { rtol: Some(1e-3), ..k });
        accepted(ec(AlgorithmKeys::default()), "rtol alone (atol 1e-3 rtol)");
        accepted(ec(AlgorithmKeys { atol: Some(0.0), ..Default::default() }), "atol = 0");
        for bad in [-1e-9, f64::NAN, f64::INFINITY] {
            refused(ec(AlgorithmKeys { atol: Some(bad), ..Default::default() }), "atol must be >= 0");
        }
        accepted(ec(AlgorithmKeys { safety: Some(0.99), max_growth: Some(1.01), max_shrink: Some(0.99), ..Default::default() }), "law just inside");
        for k in [
            AlgorithmKeys { safety: Some(1.0), ..Default::default() },
            AlgorithmKeys { max_growth: Some(1.0), ..Default::default() },
            AlgorithmKeys { max_shrink: Some(1.0), ..Default::default() },
        ] {
            refused(ec(k), "need safety < 1, max_growth > 1, max_shrink < 1");
        }
        refused(ec(AlgorithmKeys { safety: Some(0.0), ..Default::default() }), "`safety` must be a positive");
        refused(ec(AlgorithmKeys { max_growth: Some(-2.0), ..Default::default() }), "`max_growth` must be a positive");
        refused(ec(AlgorithmKeys { max_shrink: Some(0.0), ..Default::default() }), "`max_shrink` must be a positive");
        refused(ec(AlgorithmKeys { jump_resolution: Some(0.0), ..Default::default() }), "`jump_resolution` must be a positive");
        // atol_for: instance.variable patterns with an atol >= 0.
        let pattern = |k: &str, v: f64| ec(AlgorithmKeys { atol_for: [(k.to_string(), v)].into(), ..Default::default() });
        accepted(pattern("a.*", 0.0), "atol_for 0");
        for (k, v) in [("a.y", -1.0), ("a.y", f64::NAN), ("a.y", f64::INFINITY), ("ay", 1.0)] {
            refused(pattern(k, v), &format!("atol_for: `{k}` = {v}"));
        }
        // Without rtol, each error-control key alone is refused.
        use crate::scenario::OnJump;
        for k in [
            AlgorithmKeys { atol: Some(1e-6), ..Default::default() },
            AlgorithmKeys { atol_for: [("a.y".to_string(), 1.0)].into(), ..Default::default() },
            AlgorithmKeys { safety: Some(0.8), ..Default::default() },
            AlgorithmKeys { max_growth: Some(3.0), ..Default::default() },
            AlgorithmKeys { max_shrink: Some(0.1), ..Default::default() },
            AlgorithmKeys { on_jump: Some(OnJump::Restart), ..Default::default() },
            AlgorithmKeys { jump_resolution: Some(1e-9), ..Default::default() },
            AlgorithmKeys { step_law: Some(crate::scenario::StepLaw::Integral), ..Default::default() },
        ] {
            refused(algorithm(k), "need `rtol` (error control)");
        }
    }

    #[test]
    fn units_have_valid_names_timeouts_and_tolerances() {
        let one = |u: UnitDecl| Scenario::builder("dir").stop_time(1.0).unit(u);
        refused(one(UnitDecl::new("", "a.fmu")), "unit name `` must be non-empty");
        refused(one(UnitDecl::new("a.b", "a.fmu")), "unit name `a.b` must be non-empty and contain no `.`");
        let isolated = |t: Option<f64>| one(UnitDecl { hosting: Hosting::Isolated { timeout_s: t }, ..UnitDecl::new("a", "a.fmu") });
        accepted(isolated(None), "isolated, no timeout");
        accepted(isolated(Some(1e6)), "timeout_s = 1e6");
        accepted(isolated(Some(0.5)), "timeout_s = 0.5");
        for t in [1e6 * (1.0 + f64::EPSILON), -1.0, f64::NAN, f64::INFINITY] {
            refused(isolated(Some(t)), "must be a positive number of seconds (at most 1e6)");
        }
        let me = |rtol: Option<f64>, atol: Option<f64>| one(UnitDecl { interface: Interface::ModelExchange(MeOptions { rtol, atol, ..Default::default() }), ..UnitDecl::new("a", "a.fmu") });
        accepted(me(Some(0.5), Some(1e-12)), "tolerances in (0, 1)");
        accepted(me(None, None), "default tolerances");
        refused(me(Some(1.0), None), "unit `a`: rtol = 1 must be a number in (0, 1)");
        refused(me(Some(0.0), None), "unit `a`: rtol = 0 must be a number in (0, 1)");
        refused(me(None, Some(1.0)), "unit `a`: atol = 1 must be a number in (0, 1)");
        refused(me(None, Some(f64::NAN)), "unit `a`: atol = NaN must be a number in (0, 1)");
        // A setting named twice is refused in any unit, not only the first.
        let mut twice = UnitDecl::new("b", "b.fmu").set("k", 1.0).set("j", 2.0);
        twice.settings.push(Setting { variable: "j".into(), value: toml::Value::Float(3.0), origin: Origin::default() });
        refused(valid().unit(UnitDecl::new("c", "c.fmu").set("k", 1.0)).unit(twice), "unit `b`: `j` is set twice");
        // Two different settings are no setting named twice.
        accepted(valid().unit(UnitDecl::new("c", "c.fmu").set("k", 1.0).set("j", 2.0)), "two settings");
        // A connection's `to` end is checked too.
        refused(valid().connect("a.y", "au"), "`to = \"au\"` is not `instance.variable`");
    }

    #[test]
    fn the_engine_table_names_a_crank_instance_or_power_loss_patterns() {
        let e = |crank: Option<&str>, power: &[&str]| valid().engine(crank.map(String::from), power.iter().map(|s| s.to_string()).collect());
        accepted(e(Some("crank"), &[]), "a crank alone");
        accepted(e(None, &["*.power_loss"]), "power_loss alone");
        refused(e(Some(""), &[]), "[engine] crank = \"\" is not an instance name");
        refused(e(Some("crank.theta"), &[]), "[engine] crank = \"crank.theta\" is not an instance name");
        refused(e(Some("crank"), &["power_loss"]), "[engine] power_loss: `power_loss` is not `instance.variable`");
    }
}
