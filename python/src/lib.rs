//! `cosim._native`: the master's library in the Python process (PyO3). The
//! Python package `cosim` (python/cosim) is the API; this module is what it
//! calls: load and run a scenario, check it, inspect an FMU, TOML in and out,
//! and the two commands the package installs (`cosim`, the command line, and
//! `cosim-host`, the isolation host, both this library's code).
//!
//! A run steps on a worker thread with the GIL released; the calling thread
//! waits for it and every 50 ms asks Python for pending signals: the first
//! KeyboardInterrupt raises the run's own [`Interrupt`] (the run ends at its
//! next communication point, results and summary written), a second one
//! returns at once (the run still ends at its next communication point, in
//! the background).
//!
//! Must never: install a signal handler in the Python process (only the
//! `cosim` command, a process of its own, does), keep state shared between
//! runs, or pass Python objects to the master (data crosses as JSON text).

#![deny(unsafe_code)]

use cosim::interrupt::{Interrupt, SIGINT};
use cosim::observer::{Observer, View};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How often the waiting thread looks for Python signals and moves the progress bar.
const POLL: Duration = Duration::from_millis(50);

/// Where the run is: (time, share done), written by [`Watch`] and read by the waiting thread.
type Position = Arc<Mutex<(f64, Option<f64>)>>;

/// Read-only observer: the last point's time and progress, for the progress bar.
struct Watch(Position);

impl Observer for Watch {
    fn point(&mut self, view: &View) {
        if let Ok(mut p) = self.0.lock() {
            *p = (view.time, view.progress);
        }
    }
}

fn load(scenario: &Path, set: &[String], stop: Option<f64>, isolate_all: bool) -> Result<cosim::system::System, String> {
    cosim::cli::load_system(scenario, None, set, stop, isolate_all)
}

/// What Python gets back from [`run`] when the scenario does not load: exit 2 and the message.
fn bad_input(message: String) -> String {
    json!({ "exit_code": 2, "stage": "load", "error": message }).to_string()
}

/// Run `scenario` into `out`. Returns JSON: `exit_code`, `stage` (`load` when
/// the scenario was refused before anything ran, else `run`), `error` (the
/// failure), `interrupted` (a
/// KeyboardInterrupt ended it; `returned_early` when a second one did not wait
/// for the run to end). `progress(time, share)` is called from this thread
/// while the run steps.
#[pyfunction]
#[pyo3(signature = (scenario, out, set, stop, isolate_all, host, report, progress=None))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    scenario: PathBuf,
    out: PathBuf,
    set: Vec<String>,
    stop: Option<f64>,
    isolate_all: bool,
    host: Option<PathBuf>,
    report: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    let sys = match py.detach(|| load(&scenario, &set, stop, isolate_all)) {
        Ok(s) => s,
        Err(e) => return Ok(bad_input(e)),
    };
    let interrupt = Interrupt::default();
    let position: Position = Arc::new(Mutex::new((f64::NAN, None)));
    let (tx, rx) = std::sync::mpsc::channel();
    // Behind a lock only to lend it to the GIL-free waits (a receiver is not Sync).
    let rx = Mutex::new(rx);
    {
        let (interrupt, position) = (interrupt.clone(), Arc::clone(&position));
        // The run owns everything it uses, so a second Ctrl-C may stop waiting for it.
        std::thread::Builder::new()
            .name("cosim-run".into())
            .spawn(move || {
                let mut opts = cosim::run::RunOptions::new(&out);
                opts.interrupt = Some(interrupt);
                opts.host = host;
                opts.extra.push(Box::new(Watch(position)));
                if report {
                    opts.after_run = cosim::cli::after_run();
                }
                let r = cosim::run::run(&sys, opts).map(|r| {
                    let error = match &r.outcome.status {
                        cosim::algorithm::Status::Failed(f) => Some(f.to_string()),
                        _ => None,
                    };
                    (r.exit_code(), error)
                });
                let _ = tx.send(r);
            })
            .map_err(|e| PyOSError::new_err(format!("cannot start the run's thread: {e}")))?;
    }
    // End the run at its next communication point and wait for it (before an error goes to Python).
    let end_run = |py: Python<'_>| {
        interrupt.raise(SIGINT);
        py.detach(|| rx.lock().map(|r| r.recv().is_ok()).unwrap_or(false))
    };
    let mut interrupted = false;
    let result = loop {
        match py.detach(|| rx.lock().map_err(|_| std::sync::mpsc::RecvTimeoutError::Disconnected)?.recv_timeout(POLL)) {
            Ok(r) => break Some(r),
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break None,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
        }
        if let Err(e) = py.check_signals() {
            if !e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
                // Another signal handler raised: end the run, then let Python see its exception.
                end_run(py);
                return Err(e);
            }
            if interrupted {
                return Ok(json!({ "exit_code": cosim::interrupt::exit_code(SIGINT), "stage": "run", "interrupted": true, "returned_early": true }).to_string());
            }
            interrupted = true;
            interrupt.raise(SIGINT);
        }
        if let Some(cb) = &progress {
            let (t, share) = position.lock().map(|p| *p).unwrap_or((f64::NAN, None));
            if let Err(e) = cb.call1(py, (t, share)) {
                // A broken progress bar ends the run as an interrupt would, then says why.
                end_run(py);
                return Err(e);
            }
        }
    };
    match result {
        Some(Ok((code, error))) => Ok(json!({ "exit_code": code, "stage": "run", "error": error, "interrupted": interrupted }).to_string()),
        Some(Err(e)) => Err(PyOSError::new_err(format!("the run folder cannot be written: {e}"))),
        None => Err(PyOSError::new_err("the run's thread ended without a result (a panic in the master)")),
    }
}

/// The plan `cosim check` prints, as JSON: `ok`, `exit_code`, `error`, and
/// with `ok` the units, connections, propagation order, loops, Gauss-Seidel
/// order, couplings, recorded variables, algorithm, warnings and `text` (what
/// `cosim check` prints).
#[pyfunction]
#[pyo3(signature = (scenario, set, isolate_all, host))]
fn check(py: Python<'_>, scenario: PathBuf, set: Vec<String>, isolate_all: bool, host: Option<PathBuf>) -> String {
    py.detach(|| {
        let sys = match load(&scenario, &set, None, isolate_all) {
            Ok(s) => s,
            Err(e) => return json!({ "ok": false, "exit_code": 2, "error": e }).to_string(),
        };
        if let Err((f, code)) = cosim::run::dry_run(&sys, host.as_deref()) {
            return json!({ "ok": false, "exit_code": code, "error": f.to_string() }).to_string();
        }
        let name = |u: &usize| sys.units[*u].name.clone();
        let units: Vec<Value> = sys
            .units
            .iter()
            .map(|p| {
                json!({
                    "name": p.name,
                    "fmu": p.fmu.source.display().to_string(),
                    "isolated": p.isolate,
                    "timeout_s": p.timeout_s,
                    "model_exchange": p.model_exchange.as_ref().map(|m| json!({"solver": m.method.name(), "rtol": m.rtol, "atol": m.atol})),
                    "feeds_through": p.has_feedthrough(),
                })
            })
            .collect();
        let connections: Vec<Value> = sys
            .scenario
            .connections
            .iter()
            .map(|c| json!({ "from": format!("{}.{}", c.from.0, c.from.1), "to": format!("{}.{}", c.to.0, c.to.1) }))
            .collect();
        let o = &sys.ordering;
        json!({
            "ok": true,
            "exit_code": 0,
            "units": units,
            "connections": connections,
            "propagation_order": o.propagation.iter().map(name).collect::<Vec<_>>(),
            "loops": o.loops.iter().map(|l| l.iter().map(name).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "gauss_seidel_order": o.gauss_seidel.iter().map(name).collect::<Vec<_>>(),
            "couplings": sys.couplings.iter().map(|c| json!({ "force": name(&c.force_unit), "motion": name(&c.motion_unit) })).collect::<Vec<_>>(),
            "recorded": sys.column_names,
            "algorithm": sys.scenario.algorithm,
            "warnings": sys.warnings,
            "text": sys.describe(),
        })
        .to_string()
    })
}

/// An FMU's description as JSON (what `cosim inspect` lists): model name, FMI
/// version, GUID, description, the co-simulation and model-exchange
/// capabilities, warnings, and every variable. `ValueError` when it cannot be read.
#[pyfunction]
fn inspect(py: Python<'_>, fmu: PathBuf) -> PyResult<String> {
    let (_dir, md) = py.detach(|| cosim::fmi::import::read_model_description(&fmu)).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let cs = &md.co_simulation;
    let co_simulation = md.has_co_simulation.then(|| {
        json!({
            "model_identifier": cs.model_identifier,
            "can_handle_variable_communication_step_size": cs.can_handle_variable_communication_step_size,
            "can_get_and_set_fmu_state": cs.can_get_and_set_fmu_state,
            "can_serialize_fmu_state": cs.can_serialize_fmu_state,
            "provides_directional_derivative": cs.provides_directional_derivative,
            "can_interpolate_inputs": cs.can_interpolate_inputs,
            "max_output_derivative_order": cs.max_output_derivative_order,
        })
    });
    let model_exchange = md.model_exchange.as_ref().map(|me| {
        json!({
            "model_identifier": me.caps.model_identifier,
            "states": me.state_names,
            "event_indicators": me.event_indicators,
            "can_get_and_set_fmu_state": me.caps.can_get_and_set_fmu_state,
            "provides_directional_derivative": me.caps.provides_directional_derivative,
            "completed_integrator_step_not_needed": me.caps.completed_integrator_step_not_needed,
        })
    });
    let variables: Vec<Value> = md
        .variables
        .iter()
        .map(|v| {
            json!({
                "name": v.name,
                "causality": v.causality.to_string(),
                "variability": v.variability.to_string(),
                "type": v.var_type.to_string(),
                "unit": v.unit,
                "start": cosim::system::System::fmt_start(&v.start),
                "description": v.description,
            })
        })
        .collect();
    Ok(json!({
        "model_name": md.model_name,
        "fmi_version": md.fmi_version,
        "guid": md.guid,
        "description": md.description,
        "co_simulation": co_simulation,
        "model_exchange": model_exchange,
        "warnings": md.warnings,
        "variables": variables,
    })
    .to_string())
}

/// TOML text as JSON text; `ValueError` naming `path` and the line when it is not TOML.
#[pyfunction]
fn toml_to_json(text: &str, path: &str) -> PyResult<String> {
    let v: toml::Table = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        PyValueError::new_err(match line {
            Some(l) => format!("{path}:{l}: {}", e.message()),
            None => format!("{path}: {}", e.message()),
        })
    })?;
    serde_json::to_string(&v).map_err(|e| PyValueError::new_err(format!("{path}: {e}")))
}

/// JSON text (an object) as TOML text; `ValueError` when TOML cannot hold it (a null).
#[pyfunction]
fn json_to_toml(text: &str) -> PyResult<String> {
    let v: toml::Table = serde_json::from_str(text).map_err(|e| PyValueError::new_err(format!("not a TOML document: {e}")))?;
    toml::to_string(&v).map_err(|e| PyValueError::new_err(format!("not a TOML document: {e}")))
}

/// The `cosim` command line, `argv` with the program name first, in this
/// process (the package's `cosim` command: a process of its own, so the CLI's
/// SIGINT / SIGTERM handlers are installed as in the binary). `exe` is the
/// command a sweep starts for its points, `host` the isolation host. Returns the exit code.
#[pyfunction]
#[pyo3(signature = (argv, exe, host))]
fn cli(py: Python<'_>, argv: Vec<String>, exe: PathBuf, host: Option<PathBuf>) -> u8 {
    let mut env = cosim::cli::Env::process();
    env.exe = exe;
    env.host = host;
    py.detach(move || cosim::cli::main(argv.into_iter().map(Into::into).collect(), &env).0)
}

/// The isolation host (the package's `cosim-host` command): `args` after the program name.
#[pyfunction]
fn host_main(py: Python<'_>, args: Vec<String>) -> u8 {
    let code = py.detach(|| cosim::fmi::host::main_with(args));
    // ExitCode has no accessor: the host's codes are 0 (its pipe closed), 1, 2 and 3.
    [0u8, 1, 2, 3].into_iter().find(|&c| std::process::ExitCode::from(c) == code).unwrap_or(1)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(inspect, m)?)?;
    m.add_function(wrap_pyfunction!(toml_to_json, m)?)?;
    m.add_function(wrap_pyfunction!(json_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(cli, m)?)?;
    m.add_function(wrap_pyfunction!(host_main, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
