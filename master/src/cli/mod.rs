//! `cosim`: the command line over the library (commands, files and exit codes
//! as README.md and master/ARCHITECTURE.md document them), feature `cli`. The
//! `cosim` binary and the Python package's `cosim` command both run [`main`]
//! with their [`Env`]: which `cosim` a sweep starts for its points, which
//! isolation host a run starts, and where the interrupt comes from.
//! Exit codes: 0 success, 1 the simulation failed after it started, 2 bad input.
//!
//! Must never: be called by the library itself, or install signal handlers
//! except through the [`Env::interrupt`] its caller gives.

mod sweep;

use crate as cosim;
use crate::interrupt::Interrupt;
use clap::{Parser, Subcommand};
use cosim::scenario::Scenario;
use cosim::system::System;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// What the command line runs in: given by the program that calls [`main`].
pub struct Env {
    /// The `cosim` command a sweep starts for each point (the binary itself;
    /// under Python the package's `cosim` command).
    pub exe: PathBuf,
    /// The isolation host (`cosim-host`) a run starts for an isolated unit;
    /// `None`: the default lookup ([`crate::run::RunOptions::host`]).
    pub host: Option<PathBuf>,
    /// Called once by a command that can be interrupted (run, local sweep, a
    /// sweep point): the interrupt it hands to the run. The binary's installs
    /// the SIGINT / SIGTERM handlers ([`install_signal_handlers`]).
    pub interrupt: Box<dyn Fn() -> Interrupt + Send + Sync>,
}

impl Env {
    /// The `cosim` binary's: itself for sweep points, the default host lookup,
    /// SIGINT / SIGTERM handlers installed when a command first asks.
    pub fn process() -> Env {
        Env {
            exe: std::env::current_exe().unwrap_or_else(|_| PathBuf::from("cosim")),
            host: None,
            interrupt: Box::new(|| {
                install_signal_handlers().unwrap_or_else(|e| {
                    eprintln!("warning: no SIGINT/SIGTERM handler ({e}): a signal ends cosim at once, without its summary");
                    Interrupt::default()
                })
            }),
        }
    }
}

/// The process's SIGINT and SIGTERM handlers, registered on the first call
/// (later calls return the same interrupt): the first signal raises the
/// interrupt, a second one ends the process at once with exit code 128 +
/// signal. Only for a command-line process (it replaces any handler a host
/// program such as Python has). Err when the operating system refuses a handler.
pub fn install_signal_handlers() -> std::io::Result<Interrupt> {
    use crate::interrupt::{SIGINT, SIGTERM};
    static GLOBAL: std::sync::OnceLock<Interrupt> = std::sync::OnceLock::new();
    if let Some(i) = GLOBAL.get() {
        return Ok(i.clone());
    }
    let i = Interrupt::default();
    let seen = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        // Registered in this order, so the first signal only sets the flags
        // and a second one (flag already set) exits at once.
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, std::sync::Arc::clone(&seen))?;
        signal_hook::flag::register(sig, std::sync::Arc::clone(&seen))?;
        signal_hook::flag::register_usize(sig, i.flag(), sig as usize)?;
    }
    Ok(GLOBAL.get_or_init(|| i).clone())
}

/// A command's exit code (0 success, 1 failed after start, 2 bad input, 128 + signal).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExitCode(pub u8);

impl ExitCode {
    /// 0.
    pub const SUCCESS: ExitCode = ExitCode(0);
    /// The code `c`.
    pub fn from(c: u8) -> ExitCode {
        ExitCode(c)
    }
}

#[derive(Parser)]
#[command(name = "cosim", version, about = "Co-simulation master for FMI 2.0 and 3.0 FMUs (co-simulation and model exchange)")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario (TOML, SSP archive or .ssd); writes DIR/results.csv, DIR/summary.json, DIR/report.html and DIR/plots/ (an engine run also DIR/report.md).
    Run {
        scenario: PathBuf,
        /// Output folder (default: results/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a parameter or input start value: UNIT.VAR=VALUE (repeatable).
        #[arg(long = "set", value_name = "UNIT.VAR=VALUE")]
        set: Vec<String>,
        /// Override the stop time [s].
        #[arg(long)]
        stop: Option<f64>,
        /// Echo every FMU log message (warnings and errors are always shown).
        #[arg(long)]
        verbose: bool,
        /// For an SSP system: a TOML file with [simulation], [algorithm], [output], [[coupling]] (replaces the archive's own).
        #[arg(long, value_name = "SIDECAR.toml")]
        algorithm: Option<PathBuf>,
        /// Run every unit in its own host process (as `isolate = true` on each [[unit]]).
        #[arg(long)]
        isolate_all: bool,
    },
    /// Validate a scenario (or an SSP system) without running it.
    Check {
        scenario: PathBuf,
        #[arg(long = "set", value_name = "UNIT.VAR=VALUE")]
        set: Vec<String>,
        /// For an SSP system: the sidecar of run settings, as for `run`.
        #[arg(long, value_name = "SIDECAR.toml")]
        algorithm: Option<PathBuf>,
        /// Instantiate every unit in its own host process, as `run --isolate-all` would.
        #[arg(long)]
        isolate_all: bool,
    },
    /// List an FMU's variables and capabilities, or an SSP system's components and connections.
    Inspect { fmu: PathBuf },
    /// Write a scenario as an SSP 1.0 archive (FMUs, connections, parameter values, default experiment).
    ExportSsp {
        scenario: PathBuf,
        /// The archive to write.
        #[arg(long)]
        out: PathBuf,
        /// Override a parameter or input start value: UNIT.VAR=VALUE (repeatable).
        #[arg(long = "set", value_name = "UNIT.VAR=VALUE")]
        set: Vec<String>,
    },
    /// Design study: the scenario at every point of a design (lists or sampled ranges), run locally or on Slurm;
    /// `cosim sweep status OUT` shows a study's progress, `--resume OUT` reruns what did not succeed.
    Sweep(Box<sweep::SweepArgs>),
}

/// A scenario file, or an SSP system (`.ssp`, `.ssd` or a folder) with its optional sidecar of run settings.
fn read_scenario(scenario: &Path, sidecar: Option<&Path>) -> Result<Scenario, String> {
    if cosim::ssp::is_ssp(scenario) {
        return cosim::ssp::load(scenario, sidecar).map_err(|e| e.to_string());
    }
    if let Some(side) = sidecar {
        return Err(format!("--algorithm {}: a sidecar of run settings goes with an SSP system, not a TOML scenario", side.display()));
    }
    Scenario::load(scenario).map_err(|e| e.to_string())
}

fn load(scenario: &Path, set: &[String], stop: Option<f64>, isolate_all: bool) -> Result<System, String> {
    load_system(scenario, None, set, stop, isolate_all)
}

/// What `cosim run|check` runs: the scenario (TOML, or an SSP system with its
/// optional `sidecar` of run settings) with `--isolate-all`, the `--set`
/// overrides and `--stop`, validated against its FMUs. `Err`: the message of
/// the CLI's exit 2 (file, line, variable).
pub fn load_system(scenario: &Path, sidecar: Option<&Path>, set: &[String], stop: Option<f64>, isolate_all: bool) -> Result<System, String> {
    let mut s = read_scenario(scenario, sidecar)?;
    if isolate_all {
        s.isolate_all();
    }
    for a in set {
        s.apply_set(a).map_err(|e| e.to_string())?;
    }
    if let Some(t) = stop {
        if !t.is_finite() {
            return Err(format!("--stop {t}: must be a finite time in seconds"));
        }
        if t <= s.start_time {
            return Err(format!("--stop {t}: must be a time after the start time {}", s.start_time));
        }
        s.stop = match s.stop {
            cosim::scenario::Stop::Cycles {
                cycles,
                settle,
                adaptive,
                ..
            } => cosim::scenario::Stop::Cycles {
                cycles,
                settle,
                max_time: Some(t),
                adaptive,
            },
            cosim::scenario::Stop::Time(_) => cosim::scenario::Stop::Time(t),
        };
    }
    let ssp = cosim::ssp::is_ssp(scenario).then(|| s.clone());
    System::build(s).map_err(|e| match &ssp {
        // Errors about the scenario generated from an SSP name the archive and its entries.
        Some(generated) => cosim::ssp::relabel(generated, scenario, &e.to_string()),
        None => e.to_string(),
    })
}

/// The command line's after-run hook (also the Python package's): every run gets `plots/timeseries.png|svg` (each recorded
/// variable against time) and `report.html` (its time-series view); an engine
/// run (a scenario with `[engine] crank`) also gets the tribologist's report
/// (`report.md`, the engine figures in `plots/`, the `engine` section of
/// `summary.json`, and `report.html` with the report's tables and figures) from
/// `engine-report`, reading that crank train.
pub fn after_run() -> Option<cosim::run::AfterRun> {
    Some(Box::new(|dir: &std::path::Path, _summary: &serde_json::Value, scenario: &cosim::scenario::Scenario| {
        // A run that failed before its first samples has nothing to plot: say so, go on.
        let overview = engine_report::time_series_overview(dir).map(|_| ()).map_err(|e| format!("time-series plots: {e}"));
        let Some(crank) = scenario.engine.as_ref().and_then(|e| e.crank.clone()) else {
            let html = engine_report::html_report(dir).map(|_| ()).map_err(|e| format!("report.html: {e}"));
            return overview.and(html);
        };
        let opts = engine_report::ReportOptions { crank, ..Default::default() };
        let metrics = engine_report::engine_report(dir, &opts).map_err(|e| format!("engine report: {e}"))?;
        engine_report::merge_into_summary(dir, &metrics).map_err(|e| format!("engine report: {e}"))?;
        overview
    }))
}

/// Print `text` to stdout; a reader that closed the pipe early (`| head`) is
/// no failure, any other write error is exit 1.
fn print_to_stdout(text: &str) -> ExitCode {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: cannot write to stdout: {e}");
            ExitCode::from(1)
        }
    }
}

/// Run the command line `args` (the program name first, as `std::env::args_os`).
pub fn main(args: Vec<OsString>, env: &Env) -> ExitCode {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match cli.cmd {
        Cmd::Run {
            scenario,
            out,
            set,
            stop,
            verbose,
            algorithm,
            isolate_all,
        } => {
            let sys = match load_system(&scenario, algorithm.as_deref(), &set, stop, isolate_all) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            let out = out.unwrap_or_else(|| {
                PathBuf::from("results").join(
                    scenario
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or("run".into()),
                )
            });
            let mut opts = cosim::run::RunOptions::new(&out);
            opts.echo_log = verbose;
            opts.progress = true;
            opts.after_run = after_run();
            opts.host = env.host.clone();
            opts.interrupt = Some((env.interrupt)());
            match cosim::run::run(&sys, opts) {
                Ok(r) => {
                    let s = &r.summary;
                    match &r.outcome.status {
                        cosim::algorithm::Status::Failed(f) if r.exit_code() == 2 => eprintln!("error: {f}"),
                        cosim::algorithm::Status::Failed(f) => {
                            eprintln!("error: simulation failed: {f}")
                        }
                        cosim::algorithm::Status::Terminated { unit, message } => {
                            eprintln!("stopped by `{unit}`: {message}")
                        }
                        cosim::algorithm::Status::Interrupted { signal } => {
                            eprintln!("interrupted by {}: results up to t = {} s written", cosim::interrupt::name(*signal), s["stop_time"])
                        }
                        cosim::algorithm::Status::Completed => {}
                    }
                    eprintln!(
                        "{}: t = {} s, {} macro steps ({} rejected), {:.3} s wall; results in {}",
                        s["status"].as_str().unwrap_or("?"),
                        s["stop_time"],
                        s["macro_steps"],
                        s["rejected_steps"],
                        r.outcome.wall_time_s,
                        out.display()
                    );
                    // What set the step size (error control only): the top three.
                    let tested: u64 = r.outcome.limiting.iter().map(|l| l.1 + l.2).sum();
                    if tested > 0 {
                        let top: Vec<String> = r
                            .outcome
                            .limiting
                            .iter()
                            .take(3)
                            .map(|(n, a, j)| format!("{n} {:.0} %", 100.0 * (a + j) as f64 / tested as f64))
                            .collect();
                        eprintln!("step limited by: {}", top.join(", "));
                    }
                    ExitCode::from(r.exit_code() as u8)
                }
                Err(e) => {
                    eprintln!("error: {}: {e}", out.display());
                    ExitCode::from(2)
                }
            }
        }
        Cmd::Sweep(a) => sweep::main(*a, env),
        Cmd::ExportSsp { scenario, out, set } => {
            let written = Scenario::load(&scenario).map_err(|e| e.to_string()).and_then(|mut s| {
                for a in &set {
                    s.apply_set(a).map_err(|e| e.to_string())?;
                }
                // The same checks as `cosim check` before anything is written.
                System::build(s.clone()).map_err(|e| e.to_string())?;
                cosim::ssp::export(&s, &out)
            });
            match written {
                Ok(()) => {
                    println!("{}: SSP 1.0 archive of {}", out.display(), scenario.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Cmd::Inspect { fmu } if cosim::ssp::is_ssp(&fmu) => match read_scenario(&fmu, None) {
            Ok(s) => {
                println!("{}: SSP system, {} components, {} connections", fmu.display(), s.units.len(), s.connections.len());
                for u in &s.units {
                    println!("component {} = {}", u.name, u.fmu.display());
                    for p in &u.settings {
                        println!("  {} = {}  ({})", p.variable, p.value, p.origin);
                    }
                }
                for c in &s.connections {
                    println!("connection {}.{} -> {}.{}", c.from.0, c.from.1, c.to.0, c.to.1);
                }
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Cmd::Check { scenario, set, algorithm, isolate_all } => match load_system(&scenario, algorithm.as_deref(), &set, None, isolate_all) {
            Ok(sys) => {
                for w in &sys.warnings {
                    eprintln!("warning: {w}");
                }
                if let Err((f, code)) = cosim::run::dry_run(&sys, env.host.as_deref()) {
                    eprintln!("error: {f}");
                    return ExitCode::from(code as u8);
                }
                let inputs: usize = sys.units.iter().map(|u| u.inputs.len()).sum();
                println!(
                    "{}: ok ({} units, {} connections, {} recorded variables)",
                    scenario.display(),
                    sys.units.len(),
                    inputs,
                    sys.column_names.len()
                );
                print!("{}", sys.describe());
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Cmd::Inspect { fmu } => match cosim::fmi::import::read_model_description(&fmu) {
            Ok((_dir, md)) => {
                // Written at once at the end: `cosim inspect X | head` closes the pipe early,
                // which is no error of the inspection.
                use std::fmt::Write as _;
                let mut text = String::new();
                let cs = &md.co_simulation;
                let _ = writeln!(text, 
                    "{} ({}), FMI {}, GUID {}",
                    md.model_name,
                    fmu.display(),
                    md.fmi_version,
                    md.guid
                );
                if !md.description.is_empty() {
                    let _ = writeln!(text, "{}", md.description);
                }
                if md.has_co_simulation {
                    let _ = writeln!(text, 
                        "co-simulation: modelIdentifier={} canHandleVariableCommunicationStepSize={} canGetAndSetFMUstate={} canSerializeFMUstate={} providesDirectionalDerivative={} canInterpolateInputs={} maxOutputDerivativeOrder={}",
                        cs.model_identifier,
                        cs.can_handle_variable_communication_step_size,
                        cs.can_get_and_set_fmu_state,
                        cs.can_serialize_fmu_state,
                        cs.provides_directional_derivative,
                        cs.can_interpolate_inputs,
                        cs.max_output_derivative_order
                    );
                }
                if let Some(me) = &md.model_exchange {
                    let _ = writeln!(text, 
                        "FMI {} model exchange{}: modelIdentifier={} states={} eventIndicators={} canGetAndSetFMUstate={} providesDirectionalDerivative={} completedIntegratorStepNotNeeded={}",
                        if md.is_fmi3() { "3.0" } else { "2.0" },
                        if md.has_co_simulation { " (kind = \"model-exchange\")" } else { " only (the master integrates it)" },
                        me.caps.model_identifier,
                        me.state_names.join(","),
                        me.event_indicators,
                        me.caps.can_get_and_set_fmu_state,
                        me.caps.provides_directional_derivative,
                        me.caps.completed_integrator_step_not_needed
                    );
                }
                for w in &md.warnings {
                    let _ = writeln!(text, "warning: {w}");
                }
                let _ = writeln!(text, 
                    "{:<28} {:<20} {:<11} {:<11} {:<10} {:<8} {:<8} {:<14} description",
                    "name", "causality", "variability", "type", "reference", "unit", "display", "start"
                );
                for v in &md.variables {
                    let _ = writeln!(text, 
                        "{:<28} {:<20} {:<11} {:<11} {:<10} {:<8} {:<8} {:<14} {}",
                        v.name,
                        v.causality,
                        v.variability,
                        v.type_name(),
                        // The FMU's own value reference (an element: its array's, and its offset).
                        v.var_ref().to_string(),
                        v.unit.as_deref().unwrap_or(""),
                        v.display_unit.as_deref().unwrap_or(""),
                        System::fmt_start(&v.start),
                        v.description
                    );
                }
                print_to_stdout(&text)
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
    }
}
