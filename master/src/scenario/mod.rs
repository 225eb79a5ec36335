//! A scenario as data: the typed [`Scenario`] a run needs, and the three ways
//! to make one, which all end in the same rule passes. The TOML reader
//! (`read.rs`: text to raw `serde` tables with spans, unknown keys refused
//! with file and line, then to a builder), the SSP reader ([`crate::ssp`],
//! to a builder) and code ([`Scenario::builder`]) fill a [`ScenarioBuilder`]
//! with the keys as written (`builder.rs`); its [`ScenarioBuilder::build`]
//! checks them by the rules (`rules.rs`, one function per rule, each error
//! naming where the key was written, an [`Origin`]) and assembles the
//! scenario. [`Scenario::to_toml`] (`write.rs`) writes one back. Paths are
//! resolved relative to the scenario's folder. Validation against the FMUs is
//! in [`crate::system`].
//!
//! Keys beyond the contract (documented here):
//! - `[simulation] start_time` (default 0), `cycles = N` (cycles of a growing
//!   variable: run until `cycle_variable` (`"instance.variable"`, e.g.
//!   `"crank.theta"`) has grown by `N * cycle_period` from its value after
//!   initialization; the run ends at the first communication point past that,
//!   so it overshoots by at most one macro step). `cycle_period` is a positive
//!   number in the variable's unit or `"<k>pi"` (`"4pi"`: a four-stroke
//!   engine's crank angle, two revolutions per cycle; `"2pi"`: one revolution);
//!   both keys are required with `cycles` (no variable or period is assumed),
//!   and may be given without it, where they say what the failure report's
//!   cycle angle is (`failure.cycle_angle_deg`).
//!   `settle_cycles = M` (M more cycles run first and are not recorded),
//!   `settle_tolerance = tol` with `settle_signals = ["crank.omega", ...]`
//!   (adaptive settling: settle until two consecutive cycles agree, at equal
//!   cycle angle, to `tol` relative to each signal's largest magnitude over the
//!   cycle; at least `max(M, 2)` cycles, at most `max_settle_cycles` (default
//!   10), after which the run records anyway with a warning), optionally with
//!   `settle_energy = ["crank.kinetic_energy", "crank.work_gas"]` (a kinetic
//!   energy and a cumulative work: each settled cycle must also change the
//!   kinetic energy by at most `settle_energy_tolerance`, default 1e-3, times
//!   the work done over it, both taken at the exact cycle boundaries),
//!   `stop_time` together with `cycles` (or `--stop`) is an upper bound on time:
//!   the run ends there successfully, with a warning saying how far it got.
//! - `[engine]`: what makes a run an engine run; without it no unit is treated
//!   as an engine, whatever its name. `crank = "crank"` names the crank-train
//!   instance whose outputs (`theta`, rad, 0 = firing TDC; `omega`, ...) the
//!   engine report reads after the run (`report.md`, the `engine` section of
//!   `summary.json`); `power_loss = ["*.power_loss"]` names the friction power
//!   outputs (patterns on `instance.variable`, at most one output per unit)
//!   whose time means over the recorded span `summary.json` gives as
//!   `instances.NAME.power_loss`.
//! - `[algorithm] threads` (Jacobi: step units on this many threads, default 1),
//!   `norm = "rms" | "max"`, `safety`, `max_growth`, `max_shrink`,
//!   `init_tolerance`, `init_max_iterations`, `max_rejections`,
//!   `on_min_step = "accept" | "fail"` (error test failing at `min_step`: step
//!   over it with a warning, the default, or fail the run),
//!   `on_jump = "restart" | "min_step"` (a defect that does not fall when the
//!   step is halved is a jump: locate it to `jump_resolution`, default `step /
//!   10`, accept the step that carries it and restart the extrapolation there,
//!   the default; or step over it at `min_step`),
//!   `step_law = "pi" | "integral"` (how an accepted step's error sets the
//!   next step: PI control, the default, or the error alone), and
//!   `[algorithm.atol_for]` (`"bearing_*.fx" = 1e-2`: absolute tolerance of the
//!   coupling variables whose source output matches; the most specific pattern, the
//!   one with the most non-wildcard characters, wins).
//! - `[unit.parameters]` may also give start values of inputs.
//! - `[[coupling]] force = "instance", motion = "instance"`: interface-Jacobian
//!   coupling between a force unit and a motion unit (see [`crate::coupling`]).
//! - `[[unit]] isolate = true`: the FMU runs in its own `cosim-host` process
//!   ([`crate::fmi::remote`]): a segfault, abort or `exit()` in its code fails
//!   the run (exit 1, results so far written) instead of killing the master;
//!   `timeout_s = X` (seconds, per call) also ends a hung call that way, and
//!   implies `isolate = true` (`isolate = false` with `timeout_s` is an error).
//!   `cosim run|check --isolate-all` isolates every unit.
//! - `[[unit]] stop_time_defined = false`: the unit is set up without a stop
//!   time (`fmi2SetupExperiment` with `stopTimeDefined = fmi2False`, FMI 3.0
//!   `fmi3EnterInitializationMode` with `stopTimeDefined = false`), for FMUs
//!   that integrate to an announced stop time on their first `fmi2DoStep`
//!   (OpenModelica 1.13's co-simulation FMUs do; fmpy announces none).
//! - `[[unit]] event_mode = true` / `early_return = true`: an FMI 3.0
//!   co-simulation unit instantiated with `eventModeUsed` (its events handled
//!   in event mode after each step that needs it) / `earlyReturnAllowed` (a
//!   step it ends early makes that time a communication point of the run);
//!   refused for units that cannot (`crate::fmi::instance::check_step_options`).
//! - `[[unit]] kind = "model-exchange" | "co-simulation"`: which interface of an
//!   FMU with both the unit uses (default co-simulation; an FMU with model
//!   exchange only needs no `kind`). A model-exchange unit is integrated by the
//!   master ([`crate::fmi`]'s `me`, [`crate::me`]) with `solver = "bdf" | "rk45"`
//!   (default `"bdf"`) to the unit's own `rtol` (default 1e-6) and `atol`
//!   (default `1e-3 * rtol`, times each state's nominal value); these three keys are
//!   refused on a co-simulation unit.
//!
//! Architecture invariant: no FMU is touched here.

mod builder;
mod read;
mod rules;
mod write;

pub use builder::{AlgorithmKeys, ConnectionKeys, CyclePeriod, OutputKeys, ScenarioBuilder, SimulationKeys, BUILT_IN_CODE};
pub use write::SETTINGS_TABLES;
pub(crate) use write::unit_options;
pub(crate) use read::{settings as read_settings, unit as read_unit, RawUnit, Source};

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A bad scenario: file, line, message.
#[derive(Debug, thiserror::Error, Clone)]
#[error("{}{}: {message}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ScenarioError {
    /// The scenario file (or the FMU, or `--set`, whatever the message is about).
    pub file: PathBuf,
    /// Line in that file, 1-based, when known.
    pub line: Option<usize>,
    /// What is wrong and, where it helps, what would be right.
    pub message: String,
}

/// Where a part of a scenario was written: a file (or what stands for one:
/// `system.ssp: SystemStructure.ssd`, `--set`, a scenario built in code) and
/// its line, when there is one. Messages about that part name it.
///
/// Where something was written is not part of what it is: two origins always
/// compare equal, so scenarios compare by content (a scenario saved with
/// [`Scenario::to_toml`] and read back equals the one saved).
#[derive(Clone, Debug, Default)]
pub struct Origin {
    /// The file, or its stand-in.
    pub file: PathBuf,
    /// Line in that file, 1-based.
    pub line: Option<usize>,
}

impl Origin {
    /// `file` at `line`.
    pub fn at(file: impl Into<PathBuf>, line: Option<usize>) -> Origin {
        Origin { file: file.into(), line }
    }

    /// The error `message` about what was written here.
    pub fn error(&self, message: impl Into<String>) -> ScenarioError {
        ScenarioError { file: self.file.clone(), line: self.line, message: message.into() }
    }

    /// `line N` for messages that point at another declaration of the same file,
    /// `elsewhere` when it has no line (built in code).
    pub fn line_text(&self) -> String {
        self.line.map_or_else(|| "elsewhere".to_string(), |l| format!("line {l}"))
    }
}

impl PartialEq for Origin {
    fn eq(&self, _: &Origin) -> bool {
        true
    }
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file.display())?;
        match self.line {
            Some(l) => write!(f, ":{l}"),
            None => Ok(()),
        }
    }
}

impl serde::Serialize for Origin {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// An interface-Jacobian coupling as declared (validated in [`crate::system`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CouplingDecl {
    /// Instance providing the directional derivatives of its force outputs.
    pub force: String,
    /// Instance with the `<F_in>__d_<k>` linearisation inputs.
    pub motion: String,
    /// Where the `[[coupling]]` table is, for messages.
    pub origin: Origin,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
/// The coupling scheme of a macro step (`[algorithm] kind`).
pub enum Kind {
    /// All units step from the same extrapolated inputs (`"jacobi"`, default; may use threads).
    Jacobi,
    /// Units step one after the other, each using the outputs of those already stepped (`"gauss-seidel"`).
    GaussSeidel,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
/// How the weighted defects of the connections make one error estimate (`[algorithm] norm`).
pub enum Norm {
    /// Root mean square over the connections (`"rms"`, default).
    Rms,
    /// Largest over the connections (`"max"`).
    Max,
}

/// Step-size control settings.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ErrorControl {
    /// Relative tolerance of the defect of each connection.
    pub rtol: f64,
    /// Absolute tolerance (default `1e-3 * rtol`), in the unit of each connection.
    pub atol: f64,
    /// `(pattern, atol)` overrides, most specific first (the first match wins).
    pub atol_for: Vec<(String, f64)>,
    /// How the connections' weighted defects are combined.
    pub norm: Norm,
    /// Safety factor of the step-size law (default 0.9).
    pub safety: f64,
    /// Largest factor by which a step may grow (default 2).
    pub max_growth: f64,
    /// Smallest factor by which a rejected step shrinks (default 0.2).
    pub max_shrink: f64,
    /// Consecutive rejections after which the run fails (default 30).
    pub max_rejections: u32,
    /// At `min_step`, accept a step whose error test fails (stepping over a
    /// discontinuity, with a warning) instead of failing the run.
    pub accept_at_min_step: bool,
    /// What a detected jump of a coupling signal does (`on_jump`).
    pub on_jump: OnJump,
    /// With [`OnJump::Restart`]: the step that carries a jump is at most this long, s.
    pub jump_resolution: f64,
    /// How an accepted step's error sets the next step (`step_law`).
    pub step_law: StepLaw,
}

/// The law that sets the next step from an accepted step's error
/// (`[algorithm] step_law`; the step controller's module doc has the formulas).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StepLaw {
    /// PI control: the error and the previous accepted step's error (`"pi"`, the default).
    Pi,
    /// Integral (elementary) control: the error alone (`"integral"`); fewer
    /// steps where the steps grow back after a steep feature (a friction
    /// reversal), the same error test.
    Integral,
}

/// What the step controller does with a jump of a coupling signal: a defect
/// that does not fall when the step is at least halved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OnJump {
    /// Accept the step with the jump, restart the extrapolation history after
    /// it and resume from the step before the rejections (the default).
    Restart,
    /// Go to `min_step` and step over the jump there (a forced step when the
    /// error test still fails), keeping the history.
    MinStep,
}

/// Validated algorithm settings.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AlgorithmConfig {
    /// Jacobi or Gauss-Seidel.
    pub kind: Kind,
    /// Order of the input extrapolation polynomial: 0 (hold), 1 or 2.
    pub extrapolation: u8,
    /// The fixed step, or the first step under error control, s.
    pub step: f64,
    /// Smallest step the controller may take, s.
    pub min_step: f64,
    /// Largest step the controller may take, s.
    pub max_step: f64,
    /// `None` = fixed step.
    pub control: Option<ErrorControl>,
    /// Threads for Jacobi steps (1: serial; results are the same bit for bit).
    pub threads: usize,
    /// Convergence tolerance of the fixed-point iteration of algebraic loops.
    pub init_tolerance: f64,
    /// Iteration limit of that fixed point.
    pub init_max_iterations: u32,
}

impl Default for AlgorithmConfig {
    fn default() -> Self {
        AlgorithmConfig {
            kind: Kind::Jacobi,
            extrapolation: 0,
            step: 1e-3,
            min_step: 1e-10,
            max_step: f64::INFINITY,
            control: None,
            threads: 1,
            init_tolerance: 1e-10,
            init_max_iterations: 100,
        }
    }
}

/// A parameter or start value given in the scenario or with `--set`.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// The variable name in the unit.
    pub variable: String,
    /// The value as written; typed against the variable in [`crate::system`].
    pub value: toml::Value,
    /// Where it came from, for messages (`file:line` or `--set`).
    pub origin: Origin,
}

#[derive(Clone, Debug, PartialEq)]
/// A `[[unit]]` table.
pub struct UnitDecl {
    /// Instance name, unique in the scenario.
    pub name: String,
    /// The FMU, relative paths resolved against the scenario's folder.
    pub fmu: PathBuf,
    /// Its `[unit.parameters]`, then the matching `--set` values.
    pub settings: Vec<Setting>,
    /// Where the table is, for messages.
    pub origin: Origin,
    /// Where the FMU runs (`isolate`, `timeout_s`, `--isolate-all`).
    pub hosting: Hosting,
    /// `stop_time_defined` (default true): whether the unit is told the stop
    /// time (`fmi2SetupExperiment` / `fmi3EnterInitializationMode`). `false`
    /// for FMUs that integrate to an announced stop time on their first step
    /// (OpenModelica 1.13's co-simulation FMUs).
    pub stop_time_defined: bool,
    /// `event_mode` and `early_return` (default false): an FMI 3.0
    /// co-simulation unit instantiated with `eventModeUsed` / `earlyReturnAllowed`.
    pub step_options: crate::fmi::unit::StepOptions,
    /// Which FMI interface it uses, with the settings only that interface has (`kind`,
    /// `solver`, `rtol`, `atol`).
    pub interface: Interface,
}

impl UnitDecl {
    /// Unit `name` of the FMU `fmu` (relative to the scenario's folder), in
    /// process, with the FMU's default interface and no settings.
    pub fn new(name: impl Into<String>, fmu: impl Into<PathBuf>) -> UnitDecl {
        UnitDecl {
            name: name.into(),
            fmu: fmu.into(),
            settings: Vec::new(),
            origin: Origin::default(),
            hosting: Hosting::InProcess,
            stop_time_defined: true,
            step_options: crate::fmi::unit::StepOptions::default(),
            interface: Interface::FmuDefault(MeOptions::default()),
        }
    }

    /// This unit with `variable` set to `value` (replacing an earlier value;
    /// settings kept in name order, as a `[unit.parameters]` table reads).
    pub fn set(mut self, variable: impl Into<String>, value: impl Into<toml::Value>) -> UnitDecl {
        let variable = variable.into();
        self.settings.retain(|s| s.variable != variable);
        let at = self.settings.partition_point(|s| s.variable < variable);
        self.settings.insert(at, Setting { variable, value: value.into(), origin: Origin::default() });
        self
    }
}

/// `[[unit]] kind` with its settings: a co-simulation unit has no solver
/// settings to give, so none can be represented.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interface {
    /// No `kind`: co-simulation when the FMU has it, else model exchange with these settings
    /// (settings given for an FMU that has co-simulation are refused by [`crate::system`]).
    FmuDefault(MeOptions),
    /// `kind = "co-simulation"`: the FMU steps itself (`fmi2DoStep`).
    CoSimulation,
    /// `kind = "model-exchange"`: the master integrates the FMU's states.
    ModelExchange(MeOptions),
}

impl Interface {
    /// The model-exchange settings as written, where the interface can take them.
    pub fn me_options(&self) -> Option<&MeOptions> {
        match self {
            Interface::FmuDefault(o) | Interface::ModelExchange(o) => Some(o),
            Interface::CoSimulation => None,
        }
    }
}

/// `solver`, `rtol`, `atol` of a model-exchange unit, as written (defaults in [`crate::system`]).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MeOptions {
    /// `solver`.
    pub solver: Option<crate::me::Method>,
    /// `rtol`.
    pub rtol: Option<f64>,
    /// `atol`.
    pub atol: Option<f64>,
}

impl MeOptions {
    /// Whether any setting was written.
    pub fn any(&self) -> bool {
        self.solver.is_some() || self.rtol.is_some() || self.atol.is_some()
    }
}

/// Where a unit's FMU runs: a timeout exists only for an isolated unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hosting {
    /// In the master's process (the default).
    InProcess,
    /// In its own `cosim-host` process (`isolate = true`, `timeout_s`, `--isolate-all`),
    /// so a crash or a hang in its code fails the run cleanly.
    Isolated {
        /// `timeout_s`: the longest any one call may take, s.
        timeout_s: Option<f64>,
    },
}

impl Hosting {
    /// Whether the unit runs in a host process.
    pub fn isolated(&self) -> bool {
        matches!(self, Hosting::Isolated { .. })
    }

    /// The per-call timeout of an isolated unit, s.
    pub fn timeout_s(&self) -> Option<f64> {
        match self {
            Hosting::Isolated { timeout_s } => *timeout_s,
            Hosting::InProcess => None,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
/// A `[[connection]]`: an output feeding an input.
pub struct ConnectionDecl {
    /// The source output, `(instance, variable)`.
    pub from: (String, String),
    /// The input it feeds, `(instance, variable)`.
    pub to: (String, String),
    /// Where the table is, for messages.
    pub origin: Origin,
}

/// When the run ends.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum Stop {
    /// At this simulation time, s (`stop_time` without `cycles`).
    Time(f64),
    /// Cycles of the scenario's [`Cycle`] variable; `max_time` caps time.
    Cycles {
        /// Recorded cycles of [`Cycle::period`] each.
        cycles: f64,
        /// Cycles run before recording (`settle_cycles`; the least number with adaptive settling).
        settle: f64,
        /// Time bound, s (`stop_time` or `--stop`).
        max_time: Option<f64>,
        /// Adaptive settling (`settle_tolerance`), else `None`: `settle` cycles.
        adaptive: Option<AdaptiveSettling>,
    },
}

impl Stop {
    /// The adaptive-settling energy tolerance, if the scenario sets the energy criterion.
    pub fn energy_tolerance(&self) -> Option<f64> {
        match self {
            Stop::Cycles { adaptive: Some(a), .. } => a.energy.as_ref().map(|e| e.tolerance),
            _ => None,
        }
    }
}

/// What a cycle is (`[simulation] cycle_variable`, `cycle_period`).
#[derive(Clone, Debug, serde::Serialize, PartialEq)]
pub struct Cycle {
    /// The growing output that counts cycles, `(instance, variable)`.
    pub variable: (String, String),
    /// How much it grows in one cycle, in its unit (`"4pi"`: 4 pi rad).
    pub period: f64,
    /// The period was written as a multiple of pi: the variable is an angle in rad.
    pub angle: bool,
}

/// `[engine]`: which units the engine conventions apply to (see the module docs).
#[derive(Clone, Debug, serde::Serialize, PartialEq)]
pub struct Engine {
    /// The crank-train instance the engine report reads (`crank`), if any.
    pub crank: Option<String>,
    /// `instance.variable` patterns of the friction power outputs (`power_loss`).
    pub power_loss: Vec<String>,
    /// Where the `[engine]` table is, for messages.
    pub origin: Origin,
}

/// Settle until the last two settling cycles agree (see the module docs).
#[derive(Clone, Debug, serde::Serialize, PartialEq)]
pub struct AdaptiveSettling {
    /// Largest relative difference between two consecutive cycles that counts as settled.
    pub tolerance: f64,
    /// Most settling cycles (`max_settle_cycles`, default 10).
    pub max_cycles: u32,
    /// `instance.variable` outputs compared between cycles.
    pub signals: Vec<(String, String)>,
    /// Energy criterion: kinetic energy and cumulative work outputs, and the tolerance.
    pub energy: Option<EnergyCriterion>,
}

/// Settled also means the kinetic energy changes by at most `tolerance` times
/// the work done in a cycle (`settle_energy`, `settle_energy_tolerance`).
#[derive(Clone, Debug, serde::Serialize, PartialEq)]
pub struct EnergyCriterion {
    /// The kinetic-energy output, `(instance, variable)`, J.
    pub kinetic: (String, String),
    /// The cumulative-work output, `(instance, variable)`, J.
    pub work: (String, String),
    /// Allowed change of kinetic energy per cycle, as a fraction of the cycle's work.
    pub tolerance: f64,
}

/// A scenario, paths resolved: read from TOML ([`Scenario::load`]), from SSP
/// ([`crate::ssp::load`]) or built in code ([`Scenario::builder`]), checked by
/// the same rules each way. Scenarios compare by content, not by where their
/// parts were written ([`Origin`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// The scenario file (for an SSP system the archive, `.ssd` or folder; for
    /// one built in code what [`ScenarioBuilder::file`] names): what messages
    /// and `summary.json` call the scenario.
    pub file: PathBuf,
    /// The folder relative paths are resolved against (FMUs, files named by
    /// String parameters): the scenario file's.
    pub dir: PathBuf,
    /// Simulation start time, s (default 0).
    pub start_time: f64,
    /// When the run ends.
    pub stop: Stop,
    /// What a cycle is (required with `cycles`).
    pub cycle: Option<Cycle>,
    /// `[engine]`: the engine conventions, `None` for a system that is not an engine.
    pub engine: Option<Engine>,
    /// The `[algorithm]` settings, validated.
    pub algorithm: AlgorithmConfig,
    /// The `[[unit]]` tables.
    pub units: Vec<UnitDecl>,
    /// The `[[connection]]` tables.
    pub connections: Vec<ConnectionDecl>,
    /// `[output] record`: `instance.variable` names or `*` patterns (`None`: every output).
    pub record: Option<Vec<String>>,
    /// `[output] interval`, s (`None`: every macro step is recorded).
    pub interval: Option<f64>,
    /// The `[[coupling]]` tables.
    pub couplings: Vec<CouplingDecl>,
    /// `[sweep.slurm]`: `sbatch` options for `cosim sweep --backend slurm`.
    pub sweep_slurm: crate::sweep::slurm::SlurmOptions,
    /// Where each section (`simulation`, `cycle_period`, `algorithm`, `output`) is, for messages.
    pub origins: SectionOrigins,
}

/// Where each section of a scenario was written, by its key. Like an
/// [`Origin`], not part of what the scenario is: always equal.
#[derive(Clone, Debug, Default)]
pub struct SectionOrigins(pub BTreeMap<&'static str, Origin>);

impl PartialEq for SectionOrigins {
    fn eq(&self, _: &SectionOrigins) -> bool {
        true
    }
}

/// Split `instance.variable` at the first dot.
pub fn split_name(s: &str) -> Option<(String, String)> {
    let (a, b) = s.split_once('.')?;
    if a.is_empty() || b.is_empty() {
        return None;
    }
    Some((a.to_string(), b.to_string()))
}

/// The smallest step that advances time by a resolvable amount at time
/// scale `t`: 16 units in the last place (16 * 2.2e-16 = 3.6e-15 relative),
/// so that steps, their differences and the extrapolation's divided
/// differences keep at least a few significant bits.
pub fn time_resolution(t: f64) -> f64 {
    16.0 * f64::EPSILON * t.abs().max(1.0)
}

impl Scenario {
    /// Checks of the algorithm settings against the run's time span and
    /// units, made after `--set` / `--stop` are applied (by [`crate::system::System::build`]):
    /// steps above the time's resolution at the largest time, the output
    /// interval not below the smallest step, threads at most the units.
    pub fn check_bounds(&self) -> Result<(), ScenarioError> {
        let err = |key: &str, message: String| self.section_origin(key).error(message);
        let end = match &self.stop {
            Stop::Time(t) => *t,
            Stop::Cycles { max_time, .. } => max_time.unwrap_or(self.start_time),
        };
        let resolution = time_resolution(self.start_time.abs().max(end.abs()));
        let a = &self.algorithm;
        let smallest = if a.control.is_some() { a.min_step } else { a.step };
        let key = if a.control.is_some() { "min_step" } else { "step" };
        if smallest < resolution {
            return Err(err(
                "algorithm",
                format!("{key} = {smallest:e} s is below the time resolution {resolution:.1e} s at t = {:e} s (16 ulp): such a step does not advance time", end.abs().max(self.start_time.abs()).max(1.0)),
            ));
        }
        if let Some(i) = self.interval {
            if i < smallest {
                return Err(err("output", format!("interval = {i:e} s is below {key} = {smallest:e} s: every output point would force a step below the smallest allowed")));
            }
        }
        if a.threads > self.units.len() {
            return Err(err("algorithm", format!("threads = {} exceeds the {} units of the scenario (one unit per thread at most)", a.threads, self.units.len())));
        }
        Ok(())
    }

    /// Read and parse a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let src = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: path.to_path_buf(),
            line: None,
            message: format!("cannot read: {e}"),
        })?;
        Scenario::parse(&src, path)
    }

    /// Parse scenario text; `path` is used for messages and to resolve FMU paths.
    pub fn parse(src: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        read::scenario(src, path)
    }

    /// A scenario made in code, relative paths resolved against `dir`; its
    /// [`ScenarioBuilder::build`] checks it by the rules a file is checked by.
    pub fn builder(dir: impl Into<PathBuf>) -> ScenarioBuilder {
        ScenarioBuilder::new(dir.into())
    }

    /// Where section `key` (`simulation`, `cycle_period`, `algorithm`,
    /// `output`) was written; the scenario's file when it was not.
    pub fn section_origin(&self, key: &str) -> Origin {
        self.origins.0.get(key).cloned().unwrap_or_else(|| Origin::at(&self.file, None))
    }

    /// Isolate every unit (`--isolate-all`): each FMU in its own host process.
    pub fn isolate_all(&mut self) {
        for u in &mut self.units {
            if u.hosting == Hosting::InProcess {
                u.hosting = Hosting::Isolated { timeout_s: None };
            }
        }
    }

    /// Apply `--set UNIT.VAR=VALUE` (value parsed as TOML: `1e-3`, `true`, `"text"`;
    /// anything that is not TOML is taken as a string).
    pub fn apply_set(&mut self, arg: &str) -> Result<(), ScenarioError> {
        let err = |m: String| ScenarioError {
            file: PathBuf::from("--set"),
            line: None,
            message: m,
        };
        let (lhs, rhs) = arg
            .split_once('=')
            .ok_or_else(|| err(format!("`{arg}`: expected UNIT.VAR=VALUE")))?;
        let (unit, var) =
            split_name(lhs.trim()).ok_or_else(|| err(format!("`{lhs}`: expected UNIT.VAR")))?;
        let value = parse_value(rhs.trim());
        let u = self
            .units
            .iter_mut()
            .find(|u| u.name == unit)
            .ok_or_else(|| {
                err(format!(
                    "`{arg}`: there is no unit `{unit}` in the scenario"
                ))
            })?;
        u.settings.retain(|s| s.variable != var);
        u.settings.push(Setting {
            variable: var,
            value,
            origin: Origin::at("--set", None),
        });
        Ok(())
    }
}

/// A command-line value as TOML (number, boolean, quoted string) or a bare string.
pub fn parse_value(s: &str) -> toml::Value {
    #[derive(Deserialize)]
    struct V {
        v: toml::Value,
    }
    match toml::from_str::<V>(&format!("v = {s}")) {
        Ok(v) => v.v,
        Err(_) => toml::Value::String(s.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Scenario, ScenarioError> {
        Scenario::parse(s, Path::new("dir/s.toml"))
    }

    const OK: &str = "[simulation]\nstop_time = 1.0\n[algorithm]\nstep = 1e-3\nrtol = 1e-4\n[[unit]]\nname = \"a\"\nfmu = \"a.fmu\"\n[unit.parameters]\nk = 2.0\n[[connection]]\nfrom = \"a.y\"\nto = \"a.u\"\n";

    #[test]
    fn a_step_of_exactly_the_time_resolution_is_accepted_and_one_below_refused() {
        // The resolution at t = 1 s is 16 ulp of 1, 16 * 2^-52 = 2^-48 s (by
        // hand); a step "below" it does not advance time, one equal to it does.
        let resolution = 2f64.powi(-48);
        assert_eq!(super::time_resolution(1.0), resolution);
        let text = |step: f64| format!("[simulation]\nstop_time = 1.0\n[algorithm]\nstep = {step:e}\n[[unit]]\nname = \"a\"\nfmu = \"a.fmu\"\n");
        parse(&text(resolution)).unwrap().check_bounds().unwrap_or_else(|e| panic!("a step of the resolution: {e}"));
        let below = f64::from_bits(resolution.to_bits() - 1);
        let e = parse(&text(below)).unwrap().check_bounds().unwrap_err().to_string();
        assert!(e.contains("is below the time resolution"), "{e}");
    }

    #[test]
    fn the_energy_tolerance_is_the_scenarios_and_only_with_the_energy_criterion() {
        let cycles = "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_tolerance = 1e-3\nsettle_signals = [\"crank.omega\"]";
        let energy = format!("{cycles}\nsettle_energy = [\"c.k\", \"c.w\"]\nsettle_energy_tolerance = 0.25");
        assert_eq!(parse(&OK.replace("stop_time = 1.0", &energy)).unwrap().stop.energy_tolerance(), Some(0.25));
        assert_eq!(parse(&OK.replace("stop_time = 1.0", cycles)).unwrap().stop.energy_tolerance(), None);
        assert_eq!(parse(OK).unwrap().stop.energy_tolerance(), None);
    }

    #[test]
    fn parses_the_contract_example_shape() {
        let s = parse(OK).unwrap();
        assert!(matches!(s.stop, Stop::Time(t) if t == 1.0));
        assert_eq!(s.units[0].fmu, PathBuf::from("dir/a.fmu"));
        // Line numbers counted in OK: `k = 2.0` is line 10, `[[connection]]` line 11.
        assert_eq!(s.units[0].settings[0].origin.to_string(), "dir/s.toml:10");
        assert_eq!(s.connections[0].origin.line, Some(11));
        assert_eq!(s.algorithm.control.as_ref().unwrap().rtol, 1e-4);
    }

    #[test]
    fn the_step_law_defaults_to_pi_and_a_wrong_name_is_refused() {
        let law = |text: &str| parse(text).unwrap().algorithm.control.unwrap().step_law;
        assert_eq!(law(OK), StepLaw::Pi);
        assert_eq!(law(&OK.replace("rtol = 1e-4", "rtol = 1e-4\nstep_law = \"integral\"")), StepLaw::Integral);
        assert_eq!(law(&OK.replace("rtol = 1e-4", "rtol = 1e-4\nstep_law = \"pi\"")), StepLaw::Pi);
        let e = parse(&OK.replace("rtol = 1e-4", "rtol = 1e-4\nstep_law = \"i\"")).unwrap_err().to_string();
        assert!(e.contains("step_law `i`: expected \"pi\" or \"integral\""), "{e}");
    }

    #[test]
    fn unknown_key_is_reported_with_its_line() {
        let e = parse(&OK.replace("rtol = 1e-4", "rtol = 1e-4\nrtoll = 2")).unwrap_err();
        assert_eq!(e.line, Some(6), "{e}");
        assert!(e.message.contains("rtoll"), "{e}");
    }

    #[test]
    fn atol_for_patterns_and_cycles_parse() {
        let s = parse(&OK.replace(
            "rtol = 1e-4",
            "rtol = 1e-4\n[algorithm.atol_for]\n\"a.*\" = 1e-2",
        ))
        .unwrap();
        assert_eq!(
            s.algorithm.control.unwrap().atol_for,
            vec![("a.*".to_string(), 1e-2)]
        );
        // The specific pattern wins over the wildcard whatever the order in the file.
        let s = parse(&OK.replace(
            "rtol = 1e-4",
            "rtol = 1e-4\n[algorithm.atol_for]\n\"a.*\" = 1e-2\n\"a.p_gas\" = 5.0\n\"*.*\" = 1.0",
        ))
        .unwrap();
        assert_eq!(
            s.algorithm.control.unwrap().atol_for,
            vec![("a.p_gas".to_string(), 5.0), ("a.*".to_string(), 1e-2), ("*.*".to_string(), 1.0)]
        );
        let s = parse(&OK.replace("stop_time = 1.0", "cycles = 2\nsettle_cycles = 3\ncycle_variable = \"a.y\"\ncycle_period = 6.5")).unwrap();
        assert_eq!(s.cycle, Some(Cycle { variable: ("a".into(), "y".into()), period: 6.5, angle: false }));
        match s.stop {
            Stop::Cycles {
                cycles,
                settle,
                max_time,
                adaptive,
            } => {
                assert_eq!((cycles, settle, max_time), (2.0, 3.0, None));
                assert_eq!(adaptive, None);
            }
            other => panic!("{other:?}"),
        }
        // Adaptive settling: tolerance and signals together, a sane maximum.
        let s = parse(&OK.replace(
            "stop_time = 1.0",
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_tolerance = 1e-3\nsettle_signals = [\"crank.omega\"]\nmax_settle_cycles = 6",
        ))
        .unwrap();
        match s.stop {
            Stop::Cycles { adaptive: Some(a), .. } => {
                assert_eq!((a.tolerance, a.max_cycles), (1e-3, 6));
                assert_eq!(a.signals, vec![("crank".to_string(), "omega".to_string())]);
                assert!(a.energy.is_none());
            }
            other => panic!("{other:?}"),
        }
        let s = parse(&OK.replace(
            "stop_time = 1.0",
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_tolerance = 1e-3\nsettle_signals = [\"crank.omega\"]\nsettle_energy = [\"crank.kinetic_energy\", \"crank.work_gas\"]",
        ))
        .unwrap();
        let e = match s.stop {
            Stop::Cycles { adaptive: Some(a), .. } => a.energy.unwrap(),
            other => panic!("{other:?}"),
        };
        assert_eq!((e.kinetic.1.as_str(), e.work.1.as_str(), e.tolerance), ("kinetic_energy", "work_gas", 1e-3));
        for bad in [
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_tolerance = 1e-3",
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_signals = [\"crank.omega\"]",
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_tolerance = -1\nsettle_signals = [\"crank.omega\"]",
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_tolerance = 1e-3\nsettle_signals = [\"omega\"]",
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_cycles = 4\nsettle_tolerance = 1e-3\nsettle_signals = [\"crank.omega\"]\nmax_settle_cycles = 3",
            "stop_time = 1.0\nsettle_tolerance = 1e-3",
            // The energy criterion: two outputs, a tolerance in (0, 1), only with adaptive settling.
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_tolerance = 1e-3\nsettle_signals = [\"crank.omega\"]\nsettle_energy = [\"crank.kinetic_energy\"]",
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_tolerance = 1e-3\nsettle_signals = [\"crank.omega\"]\nsettle_energy = [\"crank.kinetic_energy\", \"work\"]",
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_tolerance = 1e-3\nsettle_signals = [\"crank.omega\"]\nsettle_energy = [\"c.k\", \"c.w\"]\nsettle_energy_tolerance = 2",
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_tolerance = 1e-3\nsettle_signals = [\"crank.omega\"]\nsettle_energy_tolerance = 1e-3",
            "cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = 6.5\nsettle_energy = [\"c.k\", \"c.w\"]",
            "stop_time = 1.0\nsettle_energy = [\"c.k\", \"c.w\"]",
        ] {
            let e = parse(&OK.replace("stop_time = 1.0", bad)).unwrap_err();
            assert_eq!(e.line, Some(1), "{bad}: {e}");
        }
        let e = parse(&OK.replace("stop_time = 1.0", "")).unwrap_err();
        assert!(e.message.contains("stop_time") && e.line == Some(1), "{e}");
    }

    #[test]
    fn cycles_need_an_explicit_variable_and_period() {
        // No default: `cycles` without the keys is refused naming both, at the [simulation] line.
        for (bad, key) in [
            ("cycles = 2", "cycle_variable"),
            ("cycles = 2\ncycle_variable = \"crank.theta\"", "cycle_period"),
            ("cycles = 2\ncycle_period = \"4pi\"", "needs `cycle_variable`"),
            ("stop_time = 1.0\ncycle_variable = \"a.y\"", "cycle_period"),
        ] {
            let e = parse(&OK.replace("stop_time = 1.0", bad)).unwrap_err();
            assert!(e.line == Some(1) && e.message.contains(key), "{bad}: {e}");
        }
        // "4pi" is the four-stroke cycle, bit for bit the 4 pi the E6 results were made with.
        let period = |p: &str| parse(&OK.replace("stop_time = 1.0", &format!("cycles = 2\ncycle_variable = \"a.y\"\ncycle_period = {p}"))).map(|s| s.cycle.unwrap());
        assert_eq!(period("\"4pi\"").unwrap().period.to_bits(), (4.0 * std::f64::consts::PI).to_bits());
        assert_eq!(period("\"4pi\"").unwrap().period, 12.566370614359172);
        assert!(period("\"4pi\"").unwrap().angle);
        assert_eq!(period("\"pi\"").unwrap().period, std::f64::consts::PI);
        assert_eq!(period("\"2 pi\"").unwrap().period, 2.0 * std::f64::consts::PI);
        assert_eq!(period("3").unwrap(), Cycle { variable: ("a".into(), "y".into()), period: 3.0, angle: false });
        // A bad period names its own line (line 4: after `[simulation]`, `cycles`, `cycle_variable`).
        for bad in ["\"4 rad\"", "-1.0", "0", "\"-2pi\"", "\"pie\""] {
            let e = period(bad).unwrap_err();
            assert_eq!(e.line, Some(4), "{bad}: {e}");
            assert!(e.message.contains("cycle_period"), "{bad}: {e}");
        }
        // Given without `cycles`, the keys only say what a cycle is.
        let s = parse(&OK.replace("stop_time = 1.0", "stop_time = 1.0\ncycle_variable = \"a.y\"\ncycle_period = \"2pi\"")).unwrap();
        assert!(matches!(s.stop, Stop::Time(_)) && s.cycle.is_some());
        assert!(parse(OK).unwrap().cycle.is_none());
    }

    #[test]
    fn the_engine_table_is_explicit_and_checked() {
        // OK has 13 lines, so `[engine]` is line 14.
        assert_eq!(parse(OK).unwrap().engine, None);
        let s = parse(&format!("{OK}[engine]\ncrank = \"a\"\npower_loss = [\"*.power_loss\"]\n")).unwrap();
        let e = s.engine.unwrap();
        assert_eq!((e.crank.as_deref(), e.power_loss, e.origin.line), (Some("a"), vec!["*.power_loss".to_string()], Some(14)));
        for (bad, needle) in [
            ("crank = \"a.theta\"", "not an instance name"),
            ("power_loss = [\"power_loss\"]", "not `instance.variable`"),
            ("", "names neither"),
            ("strokes = 4", "strokes"),
        ] {
            let e = parse(&format!("{OK}[engine]\n{bad}\n")).unwrap_err();
            assert!(e.line.is_some_and(|l| l >= 14) && e.message.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn interface_and_hosting_are_sum_types_of_the_unit_keys() {
        let unit = |keys: &str| parse(&OK.replace("fmu = \"a.fmu\"", &format!("fmu = \"a.fmu\"\n{keys}"))).map(|s| (s.units[0].interface, s.units[0].hosting));
        let me = |solver, rtol| MeOptions { solver, rtol, atol: None };
        assert_eq!(unit("").unwrap(), (Interface::FmuDefault(MeOptions::default()), Hosting::InProcess));
        assert_eq!(unit("isolate = false").unwrap().1, Hosting::InProcess);
        assert_eq!(unit("isolate = true").unwrap().1, Hosting::Isolated { timeout_s: None });
        assert_eq!(unit("timeout_s = 2.5").unwrap().1, Hosting::Isolated { timeout_s: Some(2.5) });
        assert_eq!(unit("kind = \"co-simulation\"").unwrap().0, Interface::CoSimulation);
        assert_eq!(unit("kind = \"model-exchange\"\nsolver = \"rk45\"\nrtol = 1e-4").unwrap().0, Interface::ModelExchange(me(Some(crate::me::Method::Rk45), Some(1e-4))));
        // Settings without a kind are kept for an FMU with model exchange only (the system decides).
        assert_eq!(unit("rtol = 1e-5").unwrap().0, Interface::FmuDefault(me(None, Some(1e-5))));
        // What the types cannot hold is refused at the unit's line (6).
        for bad in ["isolate = false\ntimeout_s = 1.0", "kind = \"co-simulation\"\nrtol = 1e-4", "kind = \"co-simulation\"\nsolver = \"bdf\""] {
            let e = unit(bad).unwrap_err();
            assert_eq!(e.line, Some(6), "{bad}: {e}");
        }
        // --isolate-all isolates and keeps a unit's own timeout.
        let mut s = parse(&OK.replace("fmu = \"a.fmu\"", "fmu = \"a.fmu\"\ntimeout_s = 3.0")).unwrap();
        s.isolate_all();
        assert_eq!(s.units[0].hosting, Hosting::Isolated { timeout_s: Some(3.0) });
        let mut s = parse(OK).unwrap();
        s.isolate_all();
        assert_eq!(s.units[0].hosting, Hosting::Isolated { timeout_s: None });
    }

    #[test]
    fn coupling_tables_parse_and_refuse_unknown_keys() {
        // OK has 13 lines, so `[[coupling]]` is line 14.
        let s = parse(&format!(
            "{OK}[[coupling]]\nforce = \"b\"\nmotion = \"a\"\n"
        ))
        .unwrap();
        assert_eq!(
            (
                s.couplings[0].force.as_str(),
                s.couplings[0].motion.as_str(),
                s.couplings[0].origin.line
            ),
            ("b", "a", Some(14))
        );
        let e = parse(&format!(
            "{OK}[[coupling]]\nforce = \"b\"\nmotion = \"a\"\nstiff = 1\n"
        ))
        .unwrap_err();
        assert!(e.message.contains("stiff") && e.line.is_some(), "{e}");
        let e = parse(&format!("{OK}[[coupling]]\nforce = \"b\"\n")).unwrap_err();
        assert!(e.message.contains("motion"), "{e}");
    }

    #[test]
    fn set_values_parse_as_toml() {
        assert_eq!(parse_value("1e-3"), toml::Value::Float(1e-3));
        assert_eq!(parse_value("3"), toml::Value::Integer(3));
        assert_eq!(parse_value("true"), toml::Value::Boolean(true));
        assert_eq!(
            parse_value("table.csv"),
            toml::Value::String("table.csv".into())
        );
    }
}
