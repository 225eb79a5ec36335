//! The scenario builder: a scenario's keys as written, set in code or by a
//! reader (TOML, [`read`](super::read); SSP, [`crate::ssp`]), then checked by
//! the rule passes ([`rules`](super::rules)) and assembled into a
//! [`Scenario`] with the defaults filled in.
//!
//! Must never: check anything itself (every check is a rule, so a scenario
//! built in code is checked exactly as a file is), or touch an FMU.

use super::{
    rules, split_name, AdaptiveSettling, AlgorithmConfig, ConnectionDecl, CouplingDecl, Cycle, EnergyCriterion, Engine, ErrorControl, Kind, Norm, OnJump, Origin, StepLaw,
    Scenario, ScenarioError, Stop, UnitDecl,
};
use crate::sweep::slurm::SlurmOptions;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// `[simulation]` as written: every key optional, checked by the rules (see
/// the module docs of [`crate::scenario`] for what each means).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimulationKeys {
    /// `start_time`, s (default 0).
    pub start_time: Option<f64>,
    /// `stop_time`, s: the end, or with `cycles` an upper bound.
    pub stop_time: Option<f64>,
    /// `cycles`: recorded cycles.
    pub cycles: Option<f64>,
    /// `settle_cycles`: cycles run first, not recorded.
    pub settle_cycles: Option<f64>,
    /// `cycle_variable`, `"instance.variable"`.
    pub cycle_variable: Option<String>,
    /// `cycle_period`.
    pub cycle_period: Option<CyclePeriod>,
    /// `settle_tolerance`: adaptive settling.
    pub settle_tolerance: Option<f64>,
    /// `max_settle_cycles`.
    pub max_settle_cycles: Option<u32>,
    /// `settle_signals`, `"instance.variable"` each.
    pub settle_signals: Option<Vec<String>>,
    /// `settle_energy = [kinetic energy, cumulative work]`.
    pub settle_energy: Option<Vec<String>>,
    /// `settle_energy_tolerance`.
    pub settle_energy_tolerance: Option<f64>,
}

/// `cycle_period`: a number in the cycle variable's unit, or a multiple of pi
/// (`"4pi"` is `Pi(4.0)`: the variable is an angle in rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CyclePeriod {
    /// A number in the variable's unit.
    Number(f64),
    /// `k` times pi rad (`"<k>pi"`).
    Pi(f64),
}

impl CyclePeriod {
    /// The period in the variable's unit.
    pub fn value(&self) -> f64 {
        match *self {
            CyclePeriod::Number(x) => x,
            CyclePeriod::Pi(k) => k * std::f64::consts::PI,
        }
    }
}

/// `[algorithm]` as written: every key optional (defaults in
/// [`AlgorithmConfig::default`] and the module docs of [`crate::scenario`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AlgorithmKeys {
    /// `kind`.
    pub kind: Option<Kind>,
    /// `extrapolation`: 0, 1 or 2.
    pub extrapolation: Option<i64>,
    /// `step`, s.
    pub step: Option<f64>,
    /// `min_step`, s.
    pub min_step: Option<f64>,
    /// `max_step`, s.
    pub max_step: Option<f64>,
    /// `rtol`: error control when given.
    pub rtol: Option<f64>,
    /// `atol`.
    pub atol: Option<f64>,
    /// `threads`.
    pub threads: Option<i64>,
    /// `norm`.
    pub norm: Option<Norm>,
    /// `safety`.
    pub safety: Option<f64>,
    /// `max_growth`.
    pub max_growth: Option<f64>,
    /// `max_shrink`.
    pub max_shrink: Option<f64>,
    /// `init_tolerance`.
    pub init_tolerance: Option<f64>,
    /// `init_max_iterations`.
    pub init_max_iterations: Option<i64>,
    /// `max_rejections`.
    pub max_rejections: Option<i64>,
    /// `on_min_step`: `Some(true)` is `"accept"`, `Some(false)` `"fail"`.
    pub accept_at_min_step: Option<bool>,
    /// `on_jump`.
    pub on_jump: Option<OnJump>,
    /// `jump_resolution`, s.
    pub jump_resolution: Option<f64>,
    /// `step_law`.
    pub step_law: Option<StepLaw>,
    /// `[algorithm.atol_for]`: `"pattern" = atol`.
    pub atol_for: BTreeMap<String, f64>,
}

/// `[output]` as written.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OutputKeys {
    /// `record`: names or `*` patterns (`None`: every output).
    pub record: Option<Vec<String>>,
    /// `interval`, s.
    pub interval: Option<f64>,
}

/// A `[[connection]]` as written: `from` and `to` are `"instance.variable"`.
#[derive(Clone, Debug, PartialEq)]
pub struct ConnectionKeys {
    /// The source output.
    pub from: String,
    /// The input it feeds.
    pub to: String,
    /// Where it was written.
    pub origin: Origin,
}

/// A scenario's keys as written, made into a [`Scenario`] by [`ScenarioBuilder::build`]
/// (made by [`Scenario::builder`]).
#[derive(Clone, Debug)]
pub struct ScenarioBuilder {
    pub(crate) file: PathBuf,
    pub(crate) dir: PathBuf,
    pub(crate) simulation: SimulationKeys,
    pub(crate) algorithm: AlgorithmKeys,
    pub(crate) units: Vec<UnitDecl>,
    pub(crate) connections: Vec<ConnectionKeys>,
    pub(crate) output: OutputKeys,
    pub(crate) couplings: Vec<CouplingDecl>,
    pub(crate) engine: Option<Engine>,
    pub(crate) sweep_slurm: SlurmOptions,
    pub(crate) origins: BTreeMap<&'static str, Origin>,
}

/// What a scenario built in code is called in messages until [`ScenarioBuilder::file`] names it.
pub const BUILT_IN_CODE: &str = "(scenario built in code)";

impl ScenarioBuilder {
    pub(crate) fn new(dir: PathBuf) -> ScenarioBuilder {
        ScenarioBuilder {
            file: PathBuf::from(BUILT_IN_CODE),
            dir,
            simulation: SimulationKeys::default(),
            algorithm: AlgorithmKeys::default(),
            units: Vec::new(),
            connections: Vec::new(),
            output: OutputKeys::default(),
            couplings: Vec::new(),
            engine: None,
            sweep_slurm: SlurmOptions::default(),
            origins: BTreeMap::new(),
        }
    }

    /// What messages and `summary.json` call the scenario (default [`BUILT_IN_CODE`]).
    pub fn file(mut self, file: impl Into<PathBuf>) -> Self {
        self.file = file.into();
        self
    }

    /// All `[simulation]` keys at once (replacing any set before).
    pub fn simulation(mut self, keys: SimulationKeys) -> Self {
        self.simulation = keys;
        self
    }

    /// `[simulation] start_time`.
    pub fn start_time(mut self, t: f64) -> Self {
        self.simulation.start_time = Some(t);
        self
    }

    /// `[simulation] stop_time`.
    pub fn stop_time(mut self, t: f64) -> Self {
        self.simulation.stop_time = Some(t);
        self
    }

    /// `[simulation] cycles`, `settle_cycles`.
    pub fn cycles(mut self, cycles: f64, settle_cycles: f64) -> Self {
        self.simulation.cycles = Some(cycles);
        self.simulation.settle_cycles = Some(settle_cycles);
        self
    }

    /// `[simulation] cycle_variable`, `cycle_period`.
    pub fn cycle(mut self, variable: impl Into<String>, period: CyclePeriod) -> Self {
        self.simulation.cycle_variable = Some(variable.into());
        self.simulation.cycle_period = Some(period);
        self
    }

    /// All `[algorithm]` keys at once (replacing any set before).
    pub fn algorithm(mut self, keys: AlgorithmKeys) -> Self {
        self.algorithm = keys;
        self
    }

    /// `[algorithm] step`, s.
    pub fn step(mut self, h: f64) -> Self {
        self.algorithm.step = Some(h);
        self
    }

    /// A `[[unit]]`.
    pub fn unit(mut self, unit: UnitDecl) -> Self {
        self.units.push(unit);
        self
    }

    /// A `[[connection]]` from the output `from` to the input `to`, both `"instance.variable"`.
    pub fn connect(self, from: impl Into<String>, to: impl Into<String>) -> Self {
        self.connection(ConnectionKeys { from: from.into(), to: to.into(), origin: Origin::default() })
    }

    /// A `[[connection]]` with where it was written.
    pub fn connection(mut self, keys: ConnectionKeys) -> Self {
        self.connections.push(keys);
        self
    }

    /// All `[output]` keys at once.
    pub fn output(mut self, keys: OutputKeys) -> Self {
        self.output = keys;
        self
    }

    /// `[output] record`.
    pub fn record<S: Into<String>>(mut self, names: impl IntoIterator<Item = S>) -> Self {
        self.output.record = Some(names.into_iter().map(Into::into).collect());
        self
    }

    /// A `[[coupling]]` between the force unit `force` and the motion unit `motion`.
    pub fn coupling(mut self, force: impl Into<String>, motion: impl Into<String>) -> Self {
        self.couplings.push(CouplingDecl { force: force.into(), motion: motion.into(), origin: Origin::default() });
        self
    }

    /// `[engine] crank`, `power_loss`.
    pub fn engine(mut self, crank: Option<String>, power_loss: Vec<String>) -> Self {
        self.engine = Some(Engine { crank, power_loss, origin: Origin::default() });
        self
    }

    /// `[sweep.slurm]`.
    pub fn sweep_slurm(mut self, options: SlurmOptions) -> Self {
        self.sweep_slurm = options;
        self
    }

    /// Where section `key` (`simulation`, `cycle_period`, `algorithm`, `output`) was written.
    pub(crate) fn section_at(&mut self, key: &'static str, origin: Origin) {
        self.origins.insert(key, origin);
    }

    /// Check the keys by every rule ([`rules::RULES`], in order; the first
    /// broken one is the error) and make the scenario: defaults filled in,
    /// relative FMU paths resolved against the folder, and what was set in
    /// code without an origin attributed to the scenario's file.
    pub fn build(mut self) -> Result<Scenario, ScenarioError> {
        let here = Origin::at(&self.file, None);
        let unplaced = |o: &mut Origin| {
            if o.file.as_os_str().is_empty() {
                *o = here.clone();
            }
        };
        for u in &mut self.units {
            unplaced(&mut u.origin);
            u.settings.iter_mut().for_each(|s| unplaced(&mut s.origin));
            u.fmu = self.dir.join(&u.fmu);
        }
        self.connections.iter_mut().for_each(|c| unplaced(&mut c.origin));
        self.couplings.iter_mut().for_each(|c| unplaced(&mut c.origin));
        if let Some(e) = &mut self.engine {
            unplaced(&mut e.origin);
        }
        rules::check(&self)?;
        Ok(self.assemble())
    }

    /// The scenario of keys that passed every rule.
    fn assemble(self) -> Scenario {
        // The rules have checked every name is `instance.variable` (and that
        // `settle_energy` names two).
        let pair = |name: &str| split_name(name).unwrap_or_default();
        let sim = &self.simulation;
        let start_time = sim.start_time.unwrap_or(0.0);
        let cycle = match (&sim.cycle_variable, sim.cycle_period) {
            (Some(v), Some(p)) => Some(Cycle { variable: pair(v), period: p.value(), angle: matches!(p, CyclePeriod::Pi(_)) }),
            _ => None,
        };
        let stop = match sim.cycles {
            Some(cycles) => {
                let adaptive = match (sim.settle_tolerance, &sim.settle_signals) {
                    (Some(tolerance), Some(signals)) => Some(AdaptiveSettling {
                        tolerance,
                        max_cycles: sim.max_settle_cycles.unwrap_or(10),
                        signals: signals.iter().map(|n| pair(n)).collect(),
                        energy: sim.settle_energy.as_ref().map(|names| EnergyCriterion {
                            kinetic: names.first().map(|n| pair(n)).unwrap_or_default(),
                            work: names.get(1).map(|n| pair(n)).unwrap_or_default(),
                            tolerance: sim.settle_energy_tolerance.unwrap_or(1e-3),
                        }),
                    }),
                    _ => None,
                };
                Stop::Cycles { cycles, settle: sim.settle_cycles.unwrap_or(0.0), max_time: sim.stop_time, adaptive }
            }
            // The rules have checked a stop time is given without cycles.
            None => Stop::Time(sim.stop_time.unwrap_or(f64::NAN)),
        };
        Scenario {
            file: self.file,
            dir: self.dir,
            start_time,
            stop,
            cycle,
            engine: self.engine,
            algorithm: algorithm_config(&self.algorithm),
            units: self.units,
            connections: self.connections.iter().map(|c| ConnectionDecl { from: pair(&c.from), to: pair(&c.to), origin: c.origin.clone() }).collect(),
            record: self.output.record,
            interval: self.output.interval,
            couplings: self.couplings,
            sweep_slurm: self.sweep_slurm,
            origins: super::SectionOrigins(self.origins),
        }
    }
}

/// The algorithm settings of keys that passed the rules, defaults filled in.
fn algorithm_config(a: &AlgorithmKeys) -> AlgorithmConfig {
    let d = AlgorithmConfig::default();
    let step = a.step.unwrap_or(d.step);
    let control = a.rtol.map(|rtol| {
        let mut atol_for: Vec<(String, f64)> = a.atol_for.iter().map(|(k, v)| (k.clone(), *v)).collect();
        // The most specific pattern wins: most literal (non-wildcard) characters
        // first, then the name order, so `"combustion.p_gas"` overrides `"combustion.*"`.
        let literal = |p: &str| p.chars().filter(|c| *c != '*' && *c != '?').count();
        atol_for.sort_by(|a, b| literal(&b.0).cmp(&literal(&a.0)).then_with(|| a.0.cmp(&b.0)));
        ErrorControl {
            rtol,
            atol: a.atol.unwrap_or(rtol * 1e-3),
            atol_for,
            norm: a.norm.unwrap_or(Norm::Rms),
            safety: a.safety.unwrap_or(0.9),
            max_growth: a.max_growth.unwrap_or(2.0),
            max_shrink: a.max_shrink.unwrap_or(0.2),
            max_rejections: a.max_rejections.unwrap_or(30).max(1) as u32,
            accept_at_min_step: a.accept_at_min_step.unwrap_or(true),
            on_jump: a.on_jump.unwrap_or(OnJump::Restart),
            jump_resolution: a.jump_resolution.unwrap_or(0.1 * step),
            step_law: a.step_law.unwrap_or(StepLaw::Pi),
        }
    });
    AlgorithmConfig {
        kind: a.kind.unwrap_or(d.kind),
        extrapolation: a.extrapolation.map_or(d.extrapolation, |e| e as u8),
        step,
        min_step: a.min_step.unwrap_or(d.min_step),
        max_step: a.max_step.unwrap_or(d.max_step),
        control,
        threads: a.threads.map_or(d.threads, |t| t as usize),
        init_tolerance: a.init_tolerance.unwrap_or(d.init_tolerance),
        init_max_iterations: a.init_max_iterations.map_or(d.init_max_iterations, |n| n as u32),
    }
}
