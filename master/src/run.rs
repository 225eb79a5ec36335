//! The execution: instantiate a resolved [`System`], run the [`Master`] with
//! the standard observers, and write `results.csv` and `summary.json` into
//! the output folder (also after a failure: what was computed is flushed and
//! the summary says what failed, where and when).
//!
//! `summary.json` keys: `status` (`completed` | `terminated` | `failed` | `interrupted`),
//! `start_time`, `stop_time` (time reached), `macro_steps`, `rejected_steps`,
//! `wall_time_s`, `forced_steps` (accepted at `min_step` despite the error test),
//! `limiting_signals` (`[{signal, accepted, rejected}]`: how often each connection
//! had the largest weighted defect, i.e. set the step size; most frequent first),
//! `settling` (adaptive settling only: `{cycles, difference, signal, converged}`),
//! `recording.{began, time, settling_time_s, settling_cycles}` (whether recording
//! began, at which time; with settling cycles, how long settling took in seconds
//! and cycles, or how far it got when the run stopped before recording began,
//! which also warns), `scenario`, `algorithm`, `instances.NAME.{power_loss,
//! calls, call_time_s, call_time_by_function_s}` (the times, after the first attempts, estimated from one attempt in
//! [`crate::fmi::instance::TIMED_ATTEMPT_EVERY`], see [`crate::fmi::instance::CallStats`]; `power_loss`: time mean over the recorded span of the
//! unit's `[engine] power_loss` output, only for units with one), `error_estimate.{count, mean, max,
//! accepted_max, min_step, max_step}`, `results.{file, rows, columns, units, types}` (`types`: each
//! column's FMI type, `Real`, `Integer`, `Boolean`, `String`, ...),
//! `warnings`, and on failure `failure.{unit, call, time, message, log,
//! cycle_angle_deg}` (an isolated unit whose host died: `failure.crash.{signal,
//! signal_number, exit_code, description}`; killed after its `timeout_s`:
//! `failure.timeout.{timeout_s, call}`; `instances.NAME.isolated = true`; `instances.NAME.model_exchange.{solver, rtol, atol}` for a model-exchange unit); `terminated_by.{unit, message}` when a unit asked to stop;
//! `interrupted_by.{signal, time, crank_angle_deg}` when a signal ended the run.
//!
//! Files the library writes: the output folder, `plots/` and `summary.json`
//! (here), `results.csv` ([`crate::observer::CsvWriter`]), the sweep's run
//! folders and `run.log` ([`crate::sweep`]) and the FMU extraction cache
//! ([`crate::fmi::import`]). The algorithm writes none.

use crate::algorithm::{Master, Outcome, Status, StepMode};
use crate::observer::{CsvWriter, Observer, Progress, Stats};
use crate::system::System;
use serde_json::{json, Map, Value};
use std::path::{Path, PathBuf};

/// When recording began: the first point with [`crate::observer::View::recording`],
/// and the cycle angle there and at the end (for a run that settles first).
struct RecordingStart {
    /// The cycle variable, `(unit, output)`, when the run counts cycles.
    angle: Option<(usize, usize)>,
    /// The cycle angle at the initial point, rad.
    angle0: f64,
    /// The first recording point: (time, cycle angle).
    began: Option<(f64, f64)>,
    /// The last point: (time, cycle angle).
    last: (f64, f64),
}

impl RecordingStart {
    fn angle_of(&self, view: &crate::observer::View) -> f64 {
        self.angle.map_or(f64::NAN, |(u, o)| view.outputs[u][o])
    }
}

impl Observer for RecordingStart {
    /// Reads the cycle variable only (read at every point).
    fn reads_every_output(&self) -> bool {
        false
    }
    fn start(&mut self, _column_names: &[String], view: &crate::observer::View) {
        self.angle0 = self.angle_of(view);
        self.last = (view.time, self.angle0);
        if view.recording {
            self.began = Some(self.last);
        }
    }
    fn point(&mut self, view: &crate::observer::View) {
        self.last = (view.time, self.angle_of(view));
        if view.recording && self.began.is_none() {
            self.began = Some(self.last);
        }
    }
}

/// The summary's `recording` entry, and the warning of a run that stopped
/// (successfully: completed or stopped by a unit or a signal) before recording
/// began, i.e. inside its settling cycles, so that `results.csv` has no rows.
fn recording_summary(sys: &System, rec: &RecordingStart, t0: f64, status: &Status) -> (Value, Option<String>) {
    use crate::scenario::Stop;
    let period = sys.scenario.cycle.as_ref().map_or(f64::NAN, |c| c.period);
    let cycles = |a: f64| ((a - rec.angle0) / period).max(0.0);
    let settle = match &sys.scenario.stop {
        Stop::Cycles { settle, adaptive, .. } if *settle > 0.0 || adaptive.is_some() => Some((*settle, adaptive.as_ref().map(|a| a.max_cycles))),
        _ => None,
    };
    match rec.began {
        Some((t, a)) => {
            let mut v = json!({ "began": true, "time": t });
            if settle.is_some() && rec.angle.is_some() {
                v["settling_time_s"] = json!(t - t0);
                v["settling_cycles"] = json!(cycles(a));
            }
            (v, None)
        }
        None => {
            let (t, a) = rec.last;
            let mut v = json!({ "began": false, "settling_time_s": t - t0 });
            let ended_ok = !matches!(status, Status::Failed(_));
            let Some((settle, max)) = settle.filter(|_| ended_ok && rec.angle.is_some()) else {
                return (v, None);
            };
            let done = cycles(a);
            v["settling_cycles"] = json!(done);
            let need = match max {
                Some(max) => format!("adaptive settling runs at least {} and at most {max} cycles (settle_cycles, max_settle_cycles) until two consecutive cycles agree", settle.ceil().max(2.0)),
                None => format!("settle_cycles = {settle}"),
            };
            let w = format!(
                "the run stopped at t = {t} s before recording began: it was still settling ({done:.3} settling cycles in {:.6} s; {need}), so results.csv has no rows; give a later stop (stop_time, --stop) or fewer settling cycles",
                t - t0
            );
            (v, Some(w))
        }
    }
}

/// Called after a run with the output folder, the summary and the scenario
/// (plots come from the report crate through this; the scenario's `[engine]`
/// says whether the run gets the engine report).
pub type AfterRun = Box<dyn Fn(&Path, &Value, &crate::scenario::Scenario) -> Result<(), String>>;

/// How [`run`] runs a system: where it writes, what it shows, which hooks it calls.
pub struct RunOptions {
    /// The output folder (created with `plots/` if missing).
    pub out_dir: PathBuf,
    /// Echo every FMU log message to stderr (warnings and errors are always shown).
    pub echo_log: bool,
    /// Draw a progress bar on stderr (only when it is a terminal).
    pub progress: bool,
    /// Replace the scenario's step mode (tests: prescribed steps).
    pub mode: Option<StepMode>,
    /// Called once after `summary.json` is written (the binary plugs the report in here);
    /// its error is printed to stderr as a warning and does not fail the run.
    pub after_run: Option<AfterRun>,
    /// More observers (read-only).
    pub extra: Vec<Box<dyn Observer>>,
    /// A signal here ends the run at the next communication point (status `interrupted`).
    pub interrupt: Option<crate::interrupt::Interrupt>,
    /// The isolation host executable (`cosim-host`) for isolated units; `None`:
    /// `$COSIM_HOST`, else beside the running executable
    /// ([`crate::fmi::remote::host_executable`]). A program that embeds the
    /// master (the Python package, whose running executable is python) names its own.
    pub host: Option<PathBuf>,
}

impl RunOptions {
    /// Write into `out_dir`, quietly, with the scenario's step mode and no hooks.
    pub fn new(out_dir: &Path) -> RunOptions {
        RunOptions {
            out_dir: out_dir.to_path_buf(),
            echo_log: false,
            progress: false,
            mode: None,
            after_run: None,
            extra: Vec::new(),
            interrupt: None,
            host: None,
        }
    }
}

/// What a run produced.
pub struct RunReport {
    /// How the run ended, with its counters.
    pub outcome: Outcome,
    /// The content of `summary.json`.
    pub summary: Value,
    /// The extra observers of [`RunOptions::extra`], given back to be read.
    pub extra: Vec<Box<dyn Observer>>,
}

impl RunReport {
    /// Exit code per the contract (see [`exit_code`]).
    pub fn exit_code(&self) -> i32 {
        exit_code(&self.outcome.status, self.outcome.initialized, self.outcome.macro_steps)
    }
}

/// Exit code per the contract: 0 success (completed or stopped by a unit), 1
/// failed after it started, 2 bad input (instantiation or parameters refused
/// before initialization completed, a cycle variable that cannot count from
/// its start), 128 + signal when a signal ended the run.
pub fn exit_code(status: &Status, initialized: bool, macro_steps: u64) -> i32 {
    use crate::algorithm::Failure;
    match status {
        // An isolated unit whose host process crashed or hung is a failure of the unit, never bad input.
        Status::Failed(Failure::Call(c)) if c.status.host_lost() => 1,
        // An FMU that cannot be instantiated (e.g. GUID mismatch), or a unit
        // refusing its parameters before initialization is complete, is bad input.
        Status::Failed(Failure::Call(c))
            if !initialized
                && matches!(
                    c.call,
                    "fmi2Instantiate"
                        | "fmi2SetupExperiment"
                        | "fmi2SetReal"
                        | "fmi2SetInteger"
                        | "fmi2SetBoolean"
                        | "fmi2SetString"
                        | "fmi2EnterInitializationMode"
                        | "fmi3InstantiateCoSimulation"
                        | "fmi3InstantiateModelExchange"
                        | "fmi3EnterInitializationMode"
                        | "fmi3SetFloat32"
                        | "fmi3SetFloat64"
                        | "fmi3SetInt8"
                        | "fmi3SetUInt8"
                        | "fmi3SetInt16"
                        | "fmi3SetUInt16"
                        | "fmi3SetInt32"
                        | "fmi3SetUInt32"
                        | "fmi3SetInt64"
                        | "fmi3SetUInt64"
                        | "fmi3SetBoolean"
                        | "fmi3SetString"
                        | "fmi3SetBinary"
                ) =>
        {
            2
        }
        Status::Failed(Failure::CycleVariable { .. }) if macro_steps == 0 => 2,
        Status::Failed(_) => 1,
        Status::Interrupted { signal } => crate::interrupt::exit_code(*signal),
        _ => 0,
    }
}

/// What `cosim check` adds to the static checks of [`System::build`]: every
/// unit instantiated in a throwaway instance with the scenario's settings and
/// initialized (where units validate their parameters and read their files,
/// and the cycle variable's start is checked), then freed. Writes nothing.
/// `Err`: the failure a run would report before its first step, with the
/// run's exit code. Only what happens after the first step (a NaN, a unit
/// failing mid-run, the error test) is left to the run. Isolated units in
/// `host` as for [`RunOptions::host`].
pub fn dry_run(sys: &System, host: Option<&Path>) -> Result<(), (crate::algorithm::Failure, i32)> {
    let mut m = Master::with_host(sys, scenario_mode(sys), false, host).map_err(|f| {
        let code = exit_code(&Status::Failed(f.clone()), false, 0);
        (f, code)
    })?;
    let exec = crate::algorithm::Execution::start(&mut m, &mut []);
    let failed = exec.failed_at_start().cloned();
    drop(exec);
    let initialized = m.initialized();
    m.terminate_all();
    match failed {
        Some(f) => {
            let code = exit_code(&Status::Failed(f.clone()), initialized, 0);
            Err((f, code))
        }
        None => Ok(()),
    }
}

/// The declared unit of measure of every recorded column (`""` where the FMU declares none).
fn column_units(sys: &System) -> Vec<String> {
    sys.columns
        .iter()
        .map(|&(u, o)| {
            let p = &sys.units[u];
            p.fmu.md.find(&p.output_names[o]).and_then(|v| v.unit.clone()).unwrap_or_default()
        })
        .collect()
}

/// The step mode the scenario asks for.
pub fn scenario_mode(sys: &System) -> StepMode {
    match &sys.scenario.algorithm.control {
        Some(c) => StepMode::Controlled(c.clone()),
        None => StepMode::Fixed(sys.scenario.algorithm.step),
    }
}

/// The list of files a run wrote into its output folder (relative paths, one
/// a line); the next run into the folder removes exactly these first.
pub const MANIFEST: &str = "cosim-files.txt";

/// What a run into a folder written by an earlier cosim (no manifest) removes:
/// the files cosim writes there, never anything else.
const OWN_FILES: [&str; 3] = ["results.csv", "summary.json", "report.md"];

/// Remove what an earlier run left in `dir`: the files its manifest names
/// (relative paths inside `dir` only), or without a manifest the files
/// cosim writes (results, summary, report, and the PNG/SVG plots in `plots/`).
/// Other files are never touched.
fn clear_earlier_run(dir: &Path) -> std::io::Result<()> {
    let listed: Vec<PathBuf> = match std::fs::read_to_string(dir.join(MANIFEST)) {
        Ok(text) => text
            .lines()
            .map(PathBuf::from)
            .filter(|p| p.components().all(|c| matches!(c, std::path::Component::Normal(_))))
            .collect(),
        Err(_) if dir.join("summary.json").exists() => {
            let plots = std::fs::read_dir(dir.join("plots")).into_iter().flatten().flatten().map(|e| e.path());
            let plots = plots.filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("png" | "svg")));
            OWN_FILES.iter().map(PathBuf::from).chain(plots.filter_map(|p| p.strip_prefix(dir).ok().map(Path::to_path_buf))).collect()
        }
        Err(_) => Vec::new(),
    };
    for p in listed.iter().map(|p| dir.join(p)).chain([dir.join(MANIFEST)]) {
        match std::fs::remove_file(&p) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(std::io::Error::new(e.kind(), format!("{}: {e}", p.display()))),
            _ => {}
        }
    }
    Ok(())
}

/// Every file below `dir` (relative path) with its modification time.
fn files_below(dir: &Path) -> std::collections::BTreeMap<PathBuf, Option<std::time::SystemTime>> {
    fn walk(root: &Path, dir: &Path, out: &mut std::collections::BTreeMap<PathBuf, Option<std::time::SystemTime>>) {
        for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let p = e.path();
            match e.metadata() {
                Ok(m) if m.is_dir() => walk(root, &p, out),
                Ok(m) => {
                    if let Ok(rel) = p.strip_prefix(root) {
                        out.insert(rel.to_path_buf(), m.modified().ok());
                    }
                }
                Err(_) => {}
            }
        }
    }
    let mut out = std::collections::BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// Write the manifest: every file below `dir` that is new or changed since `before` (what this run wrote).
fn write_manifest(dir: &Path, before: &std::collections::BTreeMap<PathBuf, Option<std::time::SystemTime>>) -> std::io::Result<()> {
    let files: Vec<String> = files_below(dir)
        .into_iter()
        .filter(|(p, t)| p.as_os_str() != MANIFEST && before.get(p) != Some(t))
        .map(|(p, _)| p.display().to_string())
        .collect();
    std::fs::write(dir.join(MANIFEST), files.join("\n") + "\n")
}

/// Run `sys`, writing into `opts.out_dir` (what an earlier run left there is
/// removed first, see [`MANIFEST`]). `Err` only when the output folder cannot be written.
pub fn run(sys: &System, mut opts: RunOptions) -> std::io::Result<RunReport> {
    std::fs::create_dir_all(&opts.out_dir)?;
    clear_earlier_run(&opts.out_dir)?;
    let before = files_below(&opts.out_dir);
    std::fs::create_dir_all(opts.out_dir.join("plots"))?;
    for w in &sys.warnings {
        eprintln!("warning: {w}");
    }
    let csv_path = opts.out_dir.join("results.csv");
    let mut csv = CsvWriter::create(&csv_path)?;
    let power: Vec<(usize, usize, String)> = sys
        .units
        .iter()
        .enumerate()
        .filter_map(|(u, p)| p.power_loss.map(|o| (u, o, p.name.clone())))
        .collect();
    let mut stats = Stats::new(power);
    let mut progress = Progress::new();
    let mut recording = RecordingStart { angle: sys.cycle_variable, angle0: f64::NAN, began: None, last: (sys.scenario.start_time, f64::NAN) };
    let mode = opts.mode.take().unwrap_or_else(|| scenario_mode(sys));
    let mut extra = std::mem::take(&mut opts.extra);
    let (outcome, calls, logs, angle) = match Master::with_host(sys, mode, opts.echo_log, opts.host.as_deref()) {
        Err(f) => {
            let o = Outcome {
                status: Status::Failed(f),
                start_time: sys.scenario.start_time,
                end_time: sys.scenario.start_time,
                macro_steps: 0,
                rejected_steps: 0,
                wall_time_s: 0.0,
                warnings: sys.warnings.clone(),
                initialized: false,
                forced_steps: 0,
                jump_steps: 0,
                jumps: Vec::new(),
                limiting: Vec::new(),
                settling: None,
            };
            (o, Vec::new(), Vec::new(), None)
        }
        Ok(mut m) => {
            m.interrupt = opts.interrupt.clone();
            let outcome = {
                let mut obs: Vec<&mut dyn Observer> = vec![&mut csv, &mut stats, &mut recording];
                if opts.progress {
                    obs.push(&mut progress);
                }
                for e in extra.iter_mut() {
                    obs.push(e.as_mut());
                }
                m.run(&mut obs)
            };
            let logs = m.recent_logs();
            let angle = sys.cycle_variable.map(|(u, o)| m.outputs()[u][o]);
            m.terminate_all();
            (outcome, m.call_stats(), logs, angle)
        }
    };
    let csv_result = csv.close();
    let mut outcome = outcome;
    let (recording, stopped_settling) = recording_summary(sys, &recording, outcome.start_time, &outcome.status);
    if let Some(w) = stopped_settling.filter(|_| outcome.initialized) {
        eprintln!("warning: {w}");
        outcome.warnings.push(w);
    }
    let mut instances = Map::new();
    let means = stats.power_loss_means();
    for p in &sys.units {
        let mut e = Map::new();
        if let Some((_, v)) = means.iter().find(|(n, _)| *n == p.name) {
            e.insert("power_loss".into(), json!(v));
        }
        if let Some((_, c)) = calls.iter().find(|(n, _)| *n == p.name) {
            e.insert("calls".into(), json!(c.counts()));
            e.insert("call_time_s".into(), json!(c.time_s()));
            e.insert("call_time_by_function_s".into(), json!(c.times_s()));
        }
        e.insert("fmu".into(), json!(p.fmu.source.display().to_string()));
        if p.isolate {
            e.insert("isolated".into(), json!(true));
        }
        if let Some(me) = &p.model_exchange {
            e.insert("model_exchange".into(), json!({"solver": me.method.name(), "rtol": me.rtol, "atol": me.atol}));
        }
        instances.insert(p.name.clone(), Value::Object(e));
    }
    let mut summary = json!({
        "status": match outcome.status { Status::Completed => "completed", Status::Terminated { .. } => "terminated", Status::Failed(_) => "failed", Status::Interrupted { .. } => "interrupted" },
        "start_time": outcome.start_time,
        "stop_time": outcome.end_time,
        "macro_steps": outcome.macro_steps,
        "rejected_steps": outcome.rejected_steps,
        "forced_steps": outcome.forced_steps,
        "jump_steps": outcome.jump_steps,
        "jumps": outcome.jumps.iter().map(|(n, c)| json!({"signal": n, "steps": c})).collect::<Vec<_>>(),
        "limiting_signals": outcome.limiting.iter().map(|(n, a, r)| json!({"signal": n, "accepted": a, "rejected": r})).collect::<Vec<_>>(),
        "settling": outcome.settling.as_ref().map(|(r, name)| json!({"cycles": r.cycles, "difference": r.difference, "signal": name, "converged": r.converged, "kinetic_energy_change": r.kinetic_energy_change})),
        "wall_time_s": outcome.wall_time_s,
        "scenario": sys.scenario.file.display().to_string(),
        "algorithm": sys.scenario.algorithm,
        "instances": instances,
        "error_estimate": stats.errors,
        "recording": recording,
        "results": { "file": "results.csv", "rows": csv.rows, "columns": sys.column_names, "units": column_units(sys), "types": sys.column_types.iter().map(|t| t.to_string()).collect::<Vec<_>>() },
        "warnings": outcome.warnings,
    });
    match &outcome.status {
        Status::Failed(f) => {
            let (unit, call, time, mut log) = f.context();
            if let Some(u) = &unit {
                if let Some((_, l)) = logs.iter().find(|(n, _)| n == u) {
                    log.extend(l.iter().cloned());
                }
            }
            let mut fj = json!({ "unit": unit, "call": call, "time": time, "message": f.to_string(), "log": log });
            if let crate::algorithm::Failure::Call(c) = f {
                // An isolated unit's host process: how it ended.
                match c.status {
                    crate::fmi::FailStatus::Crashed(e) => {
                        fj["crash"] = match e {
                            crate::fmi::HostExit::Signal(n) => json!({ "signal": nix::sys::signal::Signal::try_from(n).map(|s| s.as_str()).unwrap_or("unknown"), "signal_number": n, "description": e.to_string() }),
                            crate::fmi::HostExit::Code(c) => json!({ "exit_code": c, "description": e.to_string() }),
                            crate::fmi::HostExit::Broken => json!({ "description": e.to_string() }),
                        }
                    }
                    crate::fmi::FailStatus::TimedOut { timeout_ms } => {
                        fj["timeout"] = json!({ "timeout_s": timeout_ms as f64 / 1000.0, "call": c.call });
                    }
                    _ => {}
                }
            }
            if let (Some(a), Some(c)) = (angle, &sys.scenario.cycle) {
                // The angle in the cycle, in degrees of a cycle of 360 x period / (2 pi)
                // degrees, centred on 0 (an engine's cycle_period = 4pi: -360..360, as the report plots it).
                let full = c.period.to_degrees();
                let deg = a.to_degrees().rem_euclid(full);
                fj["cycle_angle_deg"] = json!(if deg >= full / 2.0 { deg - full } else { deg });
            }
            summary["failure"] = fj;
        }
        Status::Terminated { unit, message } => {
            summary["terminated_by"] = json!({ "unit": unit, "message": message });
        }
        Status::Interrupted { signal } => {
            let mut ij = json!({ "signal": crate::interrupt::name(*signal), "time": outcome.end_time });
            if let Some(a) = angle {
                ij["crank_angle_deg"] = json!(a.to_degrees());
            }
            summary["interrupted_by"] = ij;
        }
        Status::Completed => {}
    }
    if let Err(e) = &csv_result {
        if let Some(w) = summary["warnings"].as_array_mut() {
            w.push(json!(format!("results.csv: {e}")));
        }
    }
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    std::fs::write(opts.out_dir.join("summary.json"), text)?;
    // A run that failed before its first row has nothing to plot or report.
    if let (Some(hook), true) = (&opts.after_run, csv.rows > 0) {
        if let Err(e) = hook(&opts.out_dir, &summary, &sys.scenario) {
            eprintln!("warning: after-run hook: {e}");
        }
    }
    write_manifest(&opts.out_dir, &before)?;
    csv_result?;
    Ok(RunReport {
        outcome,
        summary,
        extra,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm::Failure;
    use crate::fmi::{CallError, FailStatus, HostExit};

    fn call(name: &'static str, status: FailStatus) -> Status {
        Status::Failed(Failure::Call(CallError { instance: "u".into(), call: name, status, time: 0.0, messages: vec![] }))
    }

    fn cycle_fault() -> Status {
        Status::Failed(Failure::CycleVariable { variable: "crank.theta".into(), value: 0.0, time: 0.0, why: "falls".into() })
    }

    /// The exit-code contract as the book's command-line page states it: 0 a
    /// success (completed, or stopped by a unit), 1 a run that failed after it
    /// started, 2 bad input (refused before initialization ended), 128 + signal.
    #[test]
    fn exit_codes_follow_the_contract() {
        let error = FailStatus::Error;
        assert_eq!(exit_code(&Status::Completed, true, 10), 0);
        assert_eq!(exit_code(&Status::Terminated { unit: "u".into(), message: String::new() }, true, 3), 0);
        assert_eq!(exit_code(&Status::Interrupted { signal: crate::interrupt::SIGINT }, true, 3), 130);
        assert_eq!(exit_code(&Status::Interrupted { signal: crate::interrupt::SIGTERM }, true, 3), 143);
        // A unit refusing its instantiation or a setting before initialization
        // ended: bad input. The same calls failing after initialization (a
        // tunable parameter between steps) and any other call: a failed run.
        for name in ["fmi2Instantiate", "fmi2SetReal", "fmi2EnterInitializationMode", "fmi3InstantiateCoSimulation", "fmi3SetFloat64", "fmi3SetBinary"] {
            assert_eq!(exit_code(&call(name, error), false, 0), 2, "{name} before initialization");
            assert_eq!(exit_code(&call(name, error), true, 0), 1, "{name} after initialization");
        }
        assert_eq!(exit_code(&call("fmi2ExitInitializationMode", error), false, 0), 1);
        assert_eq!(exit_code(&call("fmi2DoStep", error), true, 5), 1);
        // An isolated unit whose host died or hung is never bad input.
        for lost in [FailStatus::Crashed(HostExit::Signal(11)), FailStatus::TimedOut { timeout_ms: 1000 }] {
            assert_eq!(exit_code(&call("fmi2Instantiate", lost), false, 0), 1, "{lost:?}");
        }
        // A cycle variable that cannot count from its start is bad input; one
        // that stops counting after steps is a failed run.
        assert_eq!(exit_code(&cycle_fault(), true, 0), 2);
        assert_eq!(exit_code(&cycle_fault(), true, 4), 1);
        assert_eq!(exit_code(&Status::Failed(Failure::MaxTime { time: 1.0 }), true, 4), 1);
    }

    #[test]
    fn a_report_gives_the_exit_code_of_its_outcome() {
        let outcome = |status: Status, initialized: bool, macro_steps: u64| Outcome {
            status,
            start_time: 0.0,
            end_time: 0.0,
            macro_steps,
            rejected_steps: 0,
            wall_time_s: 0.0,
            warnings: vec![],
            initialized,
            forced_steps: 0,
            jump_steps: 0,
            jumps: vec![],
            limiting: vec![],
            settling: None,
        };
        let report = |o: Outcome| RunReport { outcome: o, summary: Value::Null, extra: vec![] };
        assert_eq!(report(outcome(call("fmi2SetReal", FailStatus::Error), false, 0)).exit_code(), 2);
        assert_eq!(report(outcome(cycle_fault(), true, 0)).exit_code(), 2, "the outcome's step count is passed on");
        assert_eq!(report(outcome(Status::Interrupted { signal: crate::interrupt::SIGTERM }, true, 1)).exit_code(), 143);
        assert_eq!(report(outcome(Status::Completed, true, 1)).exit_code(), 0);
    }
}
