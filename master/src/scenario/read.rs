//! The TOML reader: scenario text to the raw tables (`serde`, unknown keys
//! refused, spans kept for line numbers), then to a [`ScenarioBuilder`],
//! whose rules check it. The names a key takes (`kind = "jacobi"`, `solver`,
//! `cycle_period = "4pi"`, ...) are read here; their values are the rules'.
//! The SSP reader ([`crate::ssp`]) reads its settings tables and unit options
//! through the same functions.
//!
//! Must never: check a value a rule checks (one place for each rule), or touch an FMU.

use super::{AlgorithmKeys, ConnectionKeys, CouplingDecl, CyclePeriod, Engine, Hosting, Interface, Kind, MeOptions, Norm, OnJump, Origin, StepLaw, OutputKeys, Scenario, ScenarioBuilder, ScenarioError, Setting, SimulationKeys, UnitDecl};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Text being read, and where it is: its file (or what stands for one) and the
/// line of that file its first line is.
pub(crate) struct Source<'a> {
    pub(crate) file: PathBuf,
    pub(crate) text: &'a str,
    pub(crate) first_line: usize,
}

impl Source<'_> {
    /// The origin of byte `offset` of the text.
    pub(crate) fn origin(&self, offset: usize) -> Origin {
        let text = &self.text[..offset.min(self.text.len())];
        Origin::at(&self.file, Some(self.first_line + text.bytes().filter(|&b| b == b'\n').count()))
    }

    /// Deserialize the text, a syntax or unknown-key error at its line.
    pub(crate) fn parse<T: serde::de::DeserializeOwned>(&self) -> Result<T, ScenarioError> {
        toml::from_str(self.text).map_err(|e| {
            let line = e.span().map(|s| self.origin(s.start).line.unwrap_or(self.first_line));
            Origin::at(&self.file, line).error(e.message())
        })
    }
}

/// Read scenario text; `path` is used for messages and to resolve FMU paths.
pub(crate) fn scenario(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
    let src = Source { file: path.to_path_buf(), text, first_line: 1 };
    let raw: RawScenario = src.parse()?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut b = Scenario::builder(dir).file(path);
    simulation(&mut b, raw.simulation, &src)?;
    if let Some(a) = raw.algorithm {
        algorithm(&mut b, a, &src)?;
    }
    for u in raw.unit {
        let origin = src.origin(u.span().start);
        b = b.unit(unit(u.into_inner(), origin, &src)?);
    }
    for c in raw.connection {
        let origin = src.origin(c.span().start);
        let c = c.into_inner();
        b = b.connection(ConnectionKeys { from: c.from, to: c.to, origin });
    }
    if let Some(o) = raw.output {
        output(&mut b, o, &src);
    }
    couplings(&mut b, raw.coupling, &src);
    if let Some(e) = raw.engine {
        engine(&mut b, e, &src);
    }
    b = b.sweep_slurm(raw.sweep.map(|s| s.slurm).unwrap_or_default());
    b.build()
}

/// The settings tables an SSP system carries (our annotation, a sidecar):
/// any of `[simulation]`, `[algorithm]`, `[output]`, `[engine]`, `[[coupling]]`.
#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSettings {
    pub(crate) simulation: Option<Spanned<RawSimulation>>,
    pub(crate) algorithm: Option<Spanned<RawAlgorithm>>,
    pub(crate) output: Option<Spanned<RawOutput>>,
    pub(crate) engine: Option<Spanned<RawEngine>>,
    pub(crate) coupling: Option<Vec<Spanned<RawCoupling>>>,
}

/// The settings tables of `src` into `b`, each replacing what `b` had.
pub(crate) fn settings(b: &mut ScenarioBuilder, src: &Source) -> Result<(), ScenarioError> {
    let raw: RawSettings = src.parse()?;
    if let Some(s) = raw.simulation {
        simulation(b, s, src)?;
    }
    if let Some(a) = raw.algorithm {
        algorithm(b, a, src)?;
    }
    if let Some(o) = raw.output {
        output(b, o, src);
    }
    if let Some(e) = raw.engine {
        engine(b, e, src);
    }
    if let Some(c) = raw.coupling {
        couplings(b, c, src);
    }
    Ok(())
}

/// `[simulation]`; a `cycle_period` that is neither a number nor `"<k>pi"` is refused at its line.
fn simulation(b: &mut ScenarioBuilder, raw: Spanned<RawSimulation>, src: &Source) -> Result<(), ScenarioError> {
    b.section_at("simulation", src.origin(raw.span().start));
    let sim = raw.into_inner();
    let cycle_period = match sim.cycle_period {
        None => None,
        Some(p) => {
            let at = src.origin(p.span().start);
            b.section_at("cycle_period", at.clone());
            Some(match p.into_inner() {
                RawPeriod::Number(x) => CyclePeriod::Number(x),
                RawPeriod::Text(t) => {
                    let k = match t.trim().strip_suffix("pi").map(str::trim) {
                        Some("") => Some(1.0),
                        Some(k) => k.parse::<f64>().ok(),
                        None => None,
                    };
                    CyclePeriod::Pi(k.ok_or_else(|| at.error(format!("cycle_period = \"{t}\": expected a number or a multiple of pi such as \"4pi\"")))?)
                }
            })
        }
    };
    b.simulation = SimulationKeys {
        start_time: sim.start_time,
        stop_time: sim.stop_time,
        cycles: sim.cycles,
        settle_cycles: sim.settle_cycles,
        cycle_variable: sim.cycle_variable,
        cycle_period,
        settle_tolerance: sim.settle_tolerance,
        max_settle_cycles: sim.max_settle_cycles,
        settle_signals: sim.settle_signals,
        settle_energy: sim.settle_energy,
        settle_energy_tolerance: sim.settle_energy_tolerance,
    };
    Ok(())
}

/// `[algorithm]`: the names of `kind`, `norm`, `on_min_step`, `on_jump`.
fn algorithm(b: &mut ScenarioBuilder, raw: Spanned<RawAlgorithm>, src: &Source) -> Result<(), ScenarioError> {
    let at = src.origin(raw.span().start);
    b.section_at("algorithm", at.clone());
    let a = raw.into_inner();
    let kind = match a.kind.as_deref() {
        None => None,
        Some("jacobi") => Some(Kind::Jacobi),
        Some("gauss-seidel") | Some("gauss_seidel") => Some(Kind::GaussSeidel),
        Some(k) => return Err(at.error(format!("algorithm kind `{k}`: expected \"jacobi\" or \"gauss-seidel\""))),
    };
    let norm = match a.norm.as_deref() {
        None => None,
        Some("rms") => Some(Norm::Rms),
        Some("max") => Some(Norm::Max),
        Some(n) => return Err(at.error(format!("norm `{n}`: expected \"rms\" or \"max\""))),
    };
    let accept_at_min_step = match a.on_min_step.as_deref() {
        None => None,
        Some("accept") => Some(true),
        Some("fail") => Some(false),
        Some(o) => return Err(at.error(format!("on_min_step `{o}`: expected \"accept\" or \"fail\""))),
    };
    let on_jump = match a.on_jump.as_deref() {
        None => None,
        Some("restart") => Some(OnJump::Restart),
        Some("min_step") => Some(OnJump::MinStep),
        Some(o) => return Err(at.error(format!("on_jump `{o}`: expected \"restart\" or \"min_step\""))),
    };
    let step_law = match a.step_law.as_deref() {
        None => None,
        Some("pi") => Some(StepLaw::Pi),
        Some("integral") => Some(StepLaw::Integral),
        Some(o) => return Err(at.error(format!("step_law `{o}`: expected \"pi\" or \"integral\""))),
    };
    b.algorithm = AlgorithmKeys {
        kind,
        extrapolation: a.extrapolation,
        step: a.step,
        min_step: a.min_step,
        max_step: a.max_step,
        rtol: a.rtol,
        atol: a.atol,
        threads: a.threads,
        norm,
        safety: a.safety,
        max_growth: a.max_growth,
        max_shrink: a.max_shrink,
        init_tolerance: a.init_tolerance,
        init_max_iterations: a.init_max_iterations,
        max_rejections: a.max_rejections,
        accept_at_min_step,
        on_jump,
        jump_resolution: a.jump_resolution,
        step_law,
        atol_for: a.atol_for,
    };
    Ok(())
}

/// A `[[unit]]` table (written at `origin`; its parameters' lines from `src`):
/// every per-unit key is read here. What the sum types [`Hosting`] and
/// [`Interface`] cannot hold (`timeout_s` with `isolate = false`, solver
/// settings on a co-simulation unit) and names that are not a solver or a
/// kind are refused at the unit's line.
pub(crate) fn unit(u: RawUnit, origin: Origin, src: &Source) -> Result<UnitDecl, ScenarioError> {
    let settings = u
        .parameters
        .into_iter()
        .map(|(k, v)| Setting { variable: k, origin: src.origin(v.span().start), value: v.into_inner() })
        .collect();
    let solver = match u.solver.as_deref() {
        None => None,
        Some(k) => match crate::me::Method::parse(k) {
            Some(m) => Some(m),
            None => return Err(origin.error(format!("unit `{}`: solver = \"{k}\" is not \"bdf\" or \"rk45\"", u.name))),
        },
    };
    let me = MeOptions { solver, rtol: u.rtol, atol: u.atol };
    let interface = match u.kind.as_deref() {
        None => Interface::FmuDefault(me),
        Some("model-exchange") => Interface::ModelExchange(me),
        Some("co-simulation") if me.any() => return Err(origin.error(format!("unit `{}`: solver, rtol and atol are settings of a model-exchange unit, not of kind = \"co-simulation\"", u.name))),
        Some("co-simulation") => Interface::CoSimulation,
        Some(k) => return Err(origin.error(format!("unit `{}`: kind = \"{k}\" is not \"model-exchange\" or \"co-simulation\"", u.name))),
    };
    let hosting = match (u.isolate, u.timeout_s) {
        (Some(false), Some(_)) => {
            return Err(origin.error(format!("unit `{}`: timeout_s needs the unit isolated (a hung call can only be abandoned in a child process): remove `isolate = false`", u.name)))
        }
        (Some(true), t) | (None, t @ Some(_)) => Hosting::Isolated { timeout_s: t },
        (_, None) => Hosting::InProcess,
    };
    let step_options = crate::fmi::unit::StepOptions { event_mode: u.event_mode.unwrap_or(false), early_return: u.early_return.unwrap_or(false) };
    Ok(UnitDecl { name: u.name, fmu: PathBuf::from(u.fmu), settings, origin, hosting, stop_time_defined: u.stop_time_defined.unwrap_or(true), step_options, interface })
}

fn output(b: &mut ScenarioBuilder, raw: Spanned<RawOutput>, src: &Source) {
    b.section_at("output", src.origin(raw.span().start));
    let o = raw.into_inner();
    b.output = OutputKeys { record: o.record, interval: o.interval };
}

/// `[[coupling]]` tables, replacing any before.
fn couplings(b: &mut ScenarioBuilder, raw: Vec<Spanned<RawCoupling>>, src: &Source) {
    b.couplings = raw
        .into_iter()
        .map(|c| {
            let origin = src.origin(c.span().start);
            let c = c.into_inner();
            CouplingDecl { force: c.force, motion: c.motion, origin }
        })
        .collect();
}

fn engine(b: &mut ScenarioBuilder, raw: Spanned<RawEngine>, src: &Source) {
    let origin = src.origin(raw.span().start);
    let e = raw.into_inner();
    b.engine = Some(Engine { crank: e.crank, power_loss: e.power_loss.unwrap_or_default(), origin });
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScenario {
    pub(crate) simulation: Spanned<RawSimulation>,
    #[serde(default)]
    pub(crate) algorithm: Option<Spanned<RawAlgorithm>>,
    #[serde(default)]
    pub(crate) unit: Vec<Spanned<RawUnit>>,
    #[serde(default)]
    pub(crate) connection: Vec<Spanned<RawConnection>>,
    #[serde(default)]
    pub(crate) output: Option<Spanned<RawOutput>>,
    /// Interface-Jacobian couplings, one per `[[coupling]]` table ([`crate::coupling`]).
    #[serde(default)]
    pub(crate) coupling: Vec<Spanned<RawCoupling>>,
    /// `[sweep.slurm]`: options of a design study on Slurm (a run ignores it).
    #[serde(default)]
    pub(crate) sweep: Option<RawSweep>,
    /// `[engine]`: the engine conventions (report, friction power), see [`super::Engine`].
    #[serde(default)]
    pub(crate) engine: Option<Spanned<RawEngine>>,
}

/// `[engine] crank = "instance", power_loss = ["pattern", ...]`.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEngine {
    pub(crate) crank: Option<String>,
    pub(crate) power_loss: Option<Vec<String>>,
}

/// `cycle_period` as written: a number, or `"<k>pi"`.
#[derive(Deserialize, Debug, Clone)]
#[serde(untagged)]
pub(crate) enum RawPeriod {
    Number(f64),
    Text(String),
}

/// `[sweep]`: what `cosim sweep` reads from the scenario.
#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSweep {
    #[serde(default)]
    pub(crate) slurm: crate::sweep::slurm::SlurmOptions,
}

/// `[[coupling]] force = "instance", motion = "instance"`.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCoupling {
    pub(crate) force: String,
    pub(crate) motion: String,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSimulation {
    pub(crate) start_time: Option<f64>,
    pub(crate) stop_time: Option<f64>,
    pub(crate) cycles: Option<f64>,
    pub(crate) settle_cycles: Option<f64>,
    pub(crate) cycle_variable: Option<String>,
    pub(crate) cycle_period: Option<Spanned<RawPeriod>>,
    pub(crate) settle_tolerance: Option<f64>,
    pub(crate) max_settle_cycles: Option<u32>,
    pub(crate) settle_signals: Option<Vec<String>>,
    /// `["unit.kinetic_energy", "unit.cumulative_work"]`: adaptive settling also
    /// needs the kinetic energy to change by at most `settle_energy_tolerance`
    /// times the work of a cycle.
    pub(crate) settle_energy: Option<Vec<String>>,
    pub(crate) settle_energy_tolerance: Option<f64>,
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAlgorithm {
    pub(crate) kind: Option<String>,
    pub(crate) extrapolation: Option<i64>,
    pub(crate) step: Option<f64>,
    pub(crate) min_step: Option<f64>,
    pub(crate) max_step: Option<f64>,
    pub(crate) rtol: Option<f64>,
    pub(crate) atol: Option<f64>,
    pub(crate) threads: Option<i64>,
    pub(crate) norm: Option<String>,
    pub(crate) safety: Option<f64>,
    pub(crate) max_growth: Option<f64>,
    pub(crate) max_shrink: Option<f64>,
    pub(crate) init_tolerance: Option<f64>,
    pub(crate) init_max_iterations: Option<i64>,
    pub(crate) max_rejections: Option<i64>,
    /// `"accept"` (default) or `"fail"`: what to do when the error test fails at `min_step`.
    pub(crate) on_min_step: Option<String>,
    /// `"restart"` (default) or `"min_step"`: what a detected jump of a coupling signal does.
    pub(crate) on_jump: Option<String>,
    /// How closely a jump is located in time with `on_jump = "restart"`, s (default `step / 10`).
    pub(crate) jump_resolution: Option<f64>,
    /// `"pi"` (default) or `"integral"`: how an accepted step's error sets the next step.
    pub(crate) step_law: Option<String>,
    /// Absolute tolerances per coupling variable: `"pattern" = atol`, where the
    /// pattern (with `*` wildcards) matches the source output `instance.variable`.
    #[serde(default)]
    pub(crate) atol_for: BTreeMap<String, f64>,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawUnit {
    pub(crate) name: String,
    pub(crate) fmu: String,
    #[serde(default)]
    pub(crate) isolate: Option<bool>,
    #[serde(default)]
    pub(crate) timeout_s: Option<f64>,
    #[serde(default)]
    pub(crate) stop_time_defined: Option<bool>,
    #[serde(default)]
    pub(crate) event_mode: Option<bool>,
    #[serde(default)]
    pub(crate) early_return: Option<bool>,
    #[serde(default)]
    pub(crate) kind: Option<String>,
    #[serde(default)]
    pub(crate) solver: Option<String>,
    #[serde(default)]
    pub(crate) rtol: Option<f64>,
    #[serde(default)]
    pub(crate) atol: Option<f64>,
    #[serde(default)]
    pub(crate) parameters: BTreeMap<String, Spanned<toml::Value>>,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawConnection {
    pub(crate) from: String,
    pub(crate) to: String,
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOutput {
    pub(crate) record: Option<Vec<String>>,
    pub(crate) interval: Option<f64>,
}
