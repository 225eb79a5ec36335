//! The safe owning wrapper of one FMU instance.
//!
//! [`Instance`] owns the component pointer, a boxed callback struct and a
//! boxed log sink (so their addresses never move while the FMU holds them),
//! and the FMU states it saved; `Drop` frees the states, then the instance.
//! Every C status becomes a `Result` in one place, `Instance::check`:
//! `fmi2OK`/`fmi2Warning` are `Ok`, `fmi2Discard`/`fmi2Error`/`fmi2Fatal`/`fmi2Pending`
//! are [`CallError`] (carrying the unit, the call, the time and the unit's last
//! log messages).
//!
//! Backends behind the one type the algorithm sees: in-process (the FMU's
//! library called directly; an FMI 3.0 FMU through [`super::local3`], with the
//! same methods and `fmi3*` names in the call counts) and remote (an isolated unit, `isolate = true`:
//! the same calls made in a `cosim-host` child process, [`super::remote`]),
//! chosen per unit by [`Instance::for_unit`]. A remote call whose host dies or
//! hangs past `timeout_s` fails with [`FailStatus::Crashed`] or
//! [`FailStatus::TimedOut`] like any failed call.
//!
//! Architecture invariant: `unsafe` only in this module's FFI calls, each with
//! a `// SAFETY:` comment; no call is made in a state the FMI 2.0 state machine forbids
//! (the algorithm drives the order; see `crate::algorithm`).

use super::ffi;
use super::import::Fmu;
use super::local3::Local3;
use super::me::{Ctx, MeSettings, MeUnit};
use super::protocol::{Payload, Request};
use super::remote::Remote;
use std::borrow::Cow;
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The FMI status of a failed call. Doc texts quote FMI 2.0.4, section 2.1.3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum FailStatus {
    /// "For `fmi2DoStep`: the slave computed successfully only a subinterval
    /// of the communication step" (or could not compute at all); retry smaller.
    Discard,
    /// "The FMU encountered an error. The simulation cannot be continued with
    /// this FMU instance."
    Error,
    /// "The model computations are irreparably corrupted for all FMU instances."
    Fatal,
    /// Asynchronous `fmi2DoStep` still running (never requested by this master).
    Pending,
    /// A status code outside the standard.
    Unknown(i32),
    /// An isolated unit's host process died during the call (not an FMI status).
    Crashed(HostExit),
    /// An isolated unit's call did not return within its `timeout_s`; the host was killed.
    TimedOut {
        /// The unit's `timeout_s`, in milliseconds.
        timeout_ms: u64,
    },
}

impl FailStatus {
    /// The failure an `fmi2Status` (or `fmi3Status`) is, `None` for `fmi2OK` and `fmi2Warning`.
    pub(super) fn of(status: ffi::fmi2Status) -> Option<FailStatus> {
        Some(match status {
            ffi::FMI2_OK | ffi::FMI2_WARNING => return None,
            ffi::FMI2_DISCARD => FailStatus::Discard,
            ffi::FMI2_ERROR => FailStatus::Error,
            ffi::FMI2_FATAL => FailStatus::Fatal,
            ffi::FMI2_PENDING => FailStatus::Pending,
            other => FailStatus::Unknown(other),
        })
    }

    /// Whether the unit's host process is gone (crashed, or killed after a timeout).
    pub fn host_lost(&self) -> bool {
        matches!(self, FailStatus::Crashed(_) | FailStatus::TimedOut { .. })
    }
}

/// How an isolated unit's host process ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum HostExit {
    /// Killed by this signal (SIGSEGV from a segfault, SIGABRT from `abort()`, ...).
    Signal(i32),
    /// Exited with this code (an `exit()` in the FMU's code).
    Code(i32),
    /// It broke the protocol (an undecodable reply) and was killed, or its end is unknown.
    Broken,
}

impl std::fmt::Display for HostExit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            HostExit::Signal(s) => match nix::sys::signal::Signal::try_from(s) {
                Ok(sig) => write!(f, "killed by {} (signal {s})", sig.as_str()),
                Err(_) => write!(f, "killed by signal {s}"),
            },
            HostExit::Code(c) => write!(f, "exited with code {c}"),
            HostExit::Broken => write!(f, "its host process sent no valid reply (killed)"),
        }
    }
}

/// A failed FMI call.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CallError {
    /// The instance name.
    pub instance: String,
    /// The FMI function, e.g. `"fmi2DoStep"`.
    pub call: &'static str,
    /// What it returned (or why it could not be called).
    pub status: FailStatus,
    /// Communication time of the call, s.
    pub time: f64,
    /// What the unit logged around the call (most recent last).
    pub messages: Vec<String>,
}

impl std::fmt::Display for CallError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (i, c, t, m) = (&self.instance, self.call, self.time, fmt_messages(&self.messages));
        match self.status {
            FailStatus::Crashed(e) => write!(f, "unit `{i}` crashed: {e} during {c} at t = {t} s{m}"),
            FailStatus::TimedOut { timeout_ms } => write!(
                f,
                "unit `{i}` hung: {c} did not return within timeout_s = {} s at t = {t} s (its host process was killed){m}",
                timeout_ms as f64 / 1000.0
            ),
            s => write!(f, "{i}: {c} returned {s:?} at t = {t} s{m}"),
        }
    }
}

impl std::error::Error for CallError {}

fn fmt_messages(m: &[String]) -> String {
    if m.is_empty() {
        String::new()
    } else {
        format!(": {}", m.join(" | "))
    }
}

/// One message an FMU logged.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct LogMessage {
    /// The FMI status the FMU logged with (`"OK"`, `"Warning"`, `"Error"`, ...).
    pub status: String,
    /// The FMU's category string (free text, e.g. `logStatusError`).
    pub category: String,
    /// The message text, formatted by the C logger.
    pub message: String,
}

/// Where an instance's log messages go. Boxed, pointed to by the component
/// environment pointer.
pub struct LogSink {
    instance: String,
    /// Echo to stderr (the master's log).
    echo: bool,
    /// Messages since the last [`Instance::take_recent`].
    pub(super) recent: Mutex<Vec<LogMessage>>,
}

fn status_name(s: c_int) -> &'static str {
    match s {
        ffi::FMI2_OK => "OK",
        ffi::FMI2_WARNING => "Warning",
        ffi::FMI2_DISCARD => "Discard",
        ffi::FMI2_ERROR => "Error",
        ffi::FMI2_FATAL => "Fatal",
        ffi::FMI2_PENDING => "Pending",
        _ => "Unknown",
    }
}

/// Called from `csrc/logger.c` with the formatted message.
#[no_mangle]
pub extern "C" fn cosim_log_message(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the FMU passes NUL-terminated strings valid for this call (FMI 2.0 sec. 2.1.5).
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let msg = LogMessage {
            status: status_name(status).into(),
            category: text(category),
            message: text(message),
        };
        if env.is_null() {
            eprintln!("[{}] {}: {}", msg.status, text(instance), msg.message);
            return;
        }
        // SAFETY: `env` is the componentEnvironment we passed to fmi2Instantiate: a
        // pointer to the boxed `LogSink` owned by the `Instance`, alive until after fmi2FreeInstance.
        let sink = unsafe { &*(env as *const LogSink) };
        if sink.echo || status >= ffi::FMI2_WARNING {
            eprintln!(
                "[{}] {} ({}): {}",
                msg.status, sink.instance, msg.category, msg.message
            );
        }
        if let Ok(mut r) = sink.recent.lock() {
            if r.len() > 64 {
                r.remove(0);
            }
            r.push(msg);
        }
    }));
}

/// Call counts and time per FMI function, for the summary.
#[derive(Clone, Debug, Default)]
pub struct CallStats {
    /// One row per FMI function, in the order of their first call. A short list
    /// scanned by pointer (the names are literals) beats a map keyed by string:
    /// this is on the path of every FMU call.
    per_function: Vec<FunctionStats>,
    /// Time spent inside the FMU's functions, all of them.
    pub time: Duration,
}

#[derive(Clone, Debug)]
struct FunctionStats {
    name: &'static str,
    calls: u64,
    time: Duration,
}

impl CallStats {
    /// Count one call of `call` that took `elapsed`.
    pub fn record(&mut self, call: &'static str, elapsed: Duration) {
        self.time += elapsed;
        let row = match self.per_function.iter().position(|f| std::ptr::eq(f.name, call) || f.name == call) {
            Some(k) => &mut self.per_function[k],
            None => {
                self.per_function.push(FunctionStats { name: call, calls: 0, time: Duration::ZERO });
                self.per_function.last_mut().expect("just pushed")
            }
        };
        row.calls += 1;
        row.time += elapsed;
    }
    /// How often `call` was made (`None`: never).
    pub fn count(&self, call: &str) -> Option<u64> {
        self.per_function.iter().find(|f| f.name == call).map(|f| f.calls)
    }
    /// Calls per FMI function name.
    pub fn counts(&self) -> std::collections::BTreeMap<&'static str, u64> {
        self.per_function.iter().map(|f| (f.name, f.calls)).collect()
    }
    /// Time per FMI function name, in seconds.
    pub fn times_s(&self) -> std::collections::BTreeMap<&'static str, f64> {
        self.per_function.iter().map(|f| (f.name, f.time.as_secs_f64())).collect()
    }
}

/// One instance of an FMU.
pub struct Instance {
    /// The instance name from the scenario (`[[unit]] name`).
    pub name: String,
    /// The FMU it is an instance of.
    pub fmu: Arc<Fmu>,
    backend: Backend,
    /// The communication time of the last call, for error context.
    pub time: f64,
    /// Call counts and time spent in the FMU (for an isolated unit: the round
    /// trip to its host, the pipes included).
    pub stats: CallStats,
    /// Whether initialization mode was left successfully (only then may the
    /// instance be terminated: FMI 2.0 state machine).
    initialized: bool,
}

/// Where the FMU's code runs.
enum Backend {
    /// In this process.
    Local(Local),
    /// An FMI 3.0 instance in this process.
    Local3(Box<Local3>),
    /// In a `cosim-host` child process.
    Remote(Box<Remote>),
}

/// An instance in this process: the component pointer and what it points to.
struct Local {
    comp: ffi::fmi2Component,
    _callbacks: Box<ffi::fmi2CallbackFunctions>,
    sink: Box<LogSink>,
    states: Vec<ffi::fmi2FMUstate>,
    /// A model-exchange instance's wrapper (its integrator and event handling, [`super::me`]).
    me: Option<Box<MeUnit>>,
}

// SAFETY: FMI 2.0 allows an instance to be called from any thread as long as
// calls to one instance are not concurrent; `Instance` methods take `&mut self`,
// so that is guaranteed by the borrow checker.
unsafe impl Send for Local {}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Instance({})", self.name)
    }
}

/// Why `fmi2Instantiate` failed.
#[derive(Debug, thiserror::Error)]
#[error("{fmu}: fmi2Instantiate of `{instance}` failed{}", fmt_messages(.messages))]
pub struct InstantiateError {
    /// The FMU, as the scenario named it.
    pub fmu: String,
    /// The instance name.
    pub instance: String,
    /// What the FMU logged before returning NULL (or why its host process could not instantiate it).
    pub messages: Vec<String>,
}

/// The result of a remote call, or the local status to check.
macro_rules! remote_or_local {
    ($self:ident, $call:expr, $req:expr, |$l:ident| $local:expr) => {
        match &mut $self.backend {
            Backend::Remote(r) => Err(r.call(&$req, $call, &$self.name, $self.time, &mut $self.stats)),
            Backend::Local($l) => Ok($local),
            // Each method serves an FMI 3.0 instance before it gets here.
            Backend::Local3(_) => Ok(ffi::FMI2_ERROR),
        }
    };
}

impl Instance {
    /// Instantiate the unit `p` plans: in a host process when it is isolated
    /// (`isolate = true`, `--isolate-all`, `timeout_s`), else in this process.
    pub fn for_unit(p: &crate::system::UnitPlan, echo_log: bool) -> Result<Instance, InstantiateError> {
        Instance::for_unit_hosted(p, echo_log, None)
    }

    /// As [`Instance::for_unit`], an isolated unit in the host executable `host`
    /// (`None`: [`super::remote::host_executable`]'s default lookup).
    pub fn for_unit_hosted(p: &crate::system::UnitPlan, echo_log: bool, host: Option<&std::path::Path>) -> Result<Instance, InstantiateError> {
        if p.isolate {
            Instance::isolated(p.fmu.clone(), &p.name, echo_log, p.timeout_s.and_then(|t| Duration::try_from_secs_f64(t).ok()), host)
        } else {
            Instance::new_local(p.fmu.clone(), &p.name, echo_log, p.model_exchange)
        }
    }

    /// `fmi2Instantiate` in a `cosim-host` child process; every call then
    /// fails cleanly if the host dies, or takes longer than `timeout`.
    pub fn isolated(fmu: Arc<Fmu>, name: &str, echo_log: bool, timeout: Option<Duration>, host: Option<&std::path::Path>) -> Result<Instance, InstantiateError> {
        if fmu.md.is_fmi3() {
            return Err(InstantiateError {
                fmu: fmu.source.display().to_string(),
                instance: name.into(),
                messages: vec!["isolated FMI 3.0 units (isolate = true, timeout_s, --isolate-all) are not supported yet; run it in-process".into()],
            });
        }
        let remote = Remote::spawn(&fmu.dir, name, echo_log, timeout, host).map_err(|messages| InstantiateError {
            fmu: fmu.source.display().to_string(),
            instance: name.into(),
            messages,
        })?;
        Ok(Instance {
            name: name.into(),
            fmu,
            backend: Backend::Remote(Box::new(remote)),
            time: 0.0,
            stats: CallStats::default(),
            initialized: false,
        })
    }

    /// Whether this instance runs in a host process.
    pub fn is_isolated(&self) -> bool {
        matches!(self.backend, Backend::Remote(_))
    }

    /// The host process id of an isolated instance.
    pub fn host_pid(&self) -> Option<u32> {
        match &self.backend {
            Backend::Remote(r) => Some(r.pid()),
            Backend::Local(_) | Backend::Local3(_) => None,
        }
    }

    /// `fmi2Instantiate` a co-simulation slave named `name` in this process.
    pub fn new(fmu: Arc<Fmu>, name: &str, echo_log: bool) -> Result<Instance, InstantiateError> {
        Instance::new_local(fmu, name, echo_log, None)
    }

    /// `fmi2Instantiate` in this process: a co-simulation slave, or with `me` a
    /// model-exchange instance that this master integrates with those settings.
    pub fn new_local(fmu: Arc<Fmu>, name: &str, echo_log: bool, me: Option<MeSettings>) -> Result<Instance, InstantiateError> {
        let fail = |messages| InstantiateError {
            fmu: fmu.source.display().to_string(),
            instance: name.into(),
            messages,
        };
        let sink = Box::new(LogSink {
            instance: name.into(),
            echo: echo_log,
            recent: Mutex::new(Vec::new()),
        });
        if fmu.md.is_fmi3() {
            let l = Local3::instantiate(&fmu, name, *sink).map_err(fail)?;
            return Ok(Instance {
                name: name.into(),
                fmu,
                backend: Backend::Local3(Box::new(l)),
                time: 0.0,
                stats: CallStats::default(),
                initialized: false,
            });
        }
        let Some(fns) = fmu.fns2() else {
            return Err(fail(vec!["no FMI 2.0 functions bound".into()]));
        };
        let wrapper = match (me, &fmu.md.model_exchange) {
            (None, _) => None,
            (Some(settings), Some(info)) => {
                let dd = info.caps.provides_directional_derivative;
                let inputs = fmu.md.variables.iter().filter(|v| v.causality == super::md::Causality::Input && v.var_type == super::md::VarType::Real).map(|v| v.vr).collect();
                match MeUnit::new(fns, info, settings, dd, inputs) {
                    Some(w) => Some(Box::new(w)),
                    None => return Err(fail(vec!["the model-exchange functions are not bound".into()])),
                }
            }
            (Some(_), None) => return Err(fail(vec!["the FMU has no <ModelExchange> interface".into()])),
        };
        let fmu_type = if wrapper.is_some() { ffi::FMI2_MODEL_EXCHANGE } else { ffi::FMI2_COSIMULATION };
        let callbacks = Box::new(ffi::fmi2CallbackFunctions {
            logger: Some(ffi::cosim_fmi2_logger),
            allocate_memory: Some(ffi::cosim_fmi2_calloc),
            free_memory: Some(ffi::cosim_fmi2_free),
            step_finished: None,
            component_environment: &*sink as *const LogSink as *mut c_void,
        });
        let cname =
            CString::new(name).map_err(|_| fail(vec!["instance name contains NUL".into()]))?;
        let guid = CString::new(fmu.md.guid.as_str())
            .map_err(|_| fail(vec!["GUID contains NUL".into()]))?;
        let uri =
            CString::new(fmu.resource_uri()).map_err(|_| fail(vec!["path contains NUL".into()]))?;
        // SAFETY: all strings are NUL-terminated and outlive the call; the callback
        // struct is boxed and owned by the returned Instance, so it stays valid for
        // the whole life of the component, as FMI 2.0 sec. 2.1.5 requires.
        let comp = unsafe {
            (fns.instantiate)(
                cname.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                ffi::FMI2_FALSE,
                ffi::FMI2_TRUE,
            )
        };
        if comp.is_null() {
            let mut msgs: Vec<String> = sink
                .recent
                .lock()
                .map(|m| m.iter().map(|m| m.message.clone()).collect())
                .unwrap_or_default();
            msgs.insert(0, "it returned NULL".into());
            return Err(fail(msgs));
        }
        Ok(Instance {
            name: name.into(),
            fmu,
            backend: Backend::Local(Local {
                comp,
                _callbacks: callbacks,
                sink,
                states: Vec::new(),
                me: wrapper,
            }),
            time: 0.0,
            stats: CallStats::default(),
            initialized: false,
        })
    }

    /// Take the messages logged since the last call of this function.
    pub fn take_recent(&self) -> Vec<LogMessage> {
        match &self.backend {
            Backend::Local(l) => l
                .sink
                .recent
                .lock()
                .map(|mut m| std::mem::take(&mut *m))
                .unwrap_or_default(),
            Backend::Local3(l) => l
                .env
                .sink
                .recent
                .lock()
                .map(|mut m| std::mem::take(&mut *m))
                .unwrap_or_default(),
            Backend::Remote(r) => r.take_recent(),
        }
    }

    /// The FMI 2.0 functions of an FMI 2.0 FMU (an error for an FMI 3.0 one,
    /// whose calls each method makes before it asks for these).
    fn f2(&self, call: &'static str) -> Result<&super::import::Fmi2Functions, CallError> {
        self.fmu.fns2().ok_or_else(|| self.not_provided(call))
    }

    /// The in-process FMI 3.0 instance, if this is one.
    fn l3(&mut self) -> Option<&mut Local3> {
        match &mut self.backend {
            Backend::Local3(l) => Some(l),
            _ => None,
        }
    }

    /// The one place where an `fmi2Status` (or `fmi3Status`: the same codes
    /// for OK, Warning, Discard, Error and Fatal) becomes a `Result`.
    fn check(
        &mut self,
        call: &'static str,
        status: ffi::fmi2Status,
        started: Instant,
    ) -> Result<(), CallError> {
        self.stats.record(call, started.elapsed());
        let Some(fail) = FailStatus::of(status) else {
            return Ok(());
        };
        let messages = self.take_recent().into_iter().map(|m| m.message).collect();
        Err(CallError {
            instance: self.name.clone(),
            call,
            status: fail,
            time: self.time,
            messages,
        })
    }

    /// The component pointer of an in-process instance (null for a remote
    /// one; callers return on [`Backend::Remote`] before they ask).
    fn local_comp(&self) -> ffi::fmi2Component {
        match &self.backend {
            Backend::Local(l) => l.comp,
            Backend::Remote(_) | Backend::Local3(_) => std::ptr::null_mut(),
        }
    }

    /// A remote call's payload, checked to be of the kind asked for.
    fn unexpected(&self, call: &'static str) -> CallError {
        CallError {
            instance: self.name.clone(),
            call,
            status: FailStatus::Crashed(HostExit::Broken),
            time: self.time,
            messages: vec!["the host process answered with the wrong kind of reply".into()],
        }
    }

    /// `fmi2SetupExperiment`: the relative `tolerance` if the unit should use one, `start` and the optional `stop` time, s.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), CallError> {
        let t = Instant::now();
        self.time = start;
        if let Some(l) = self.l3() {
            // FMI 3.0 passes these to fmi3EnterInitializationMode.
            l.experiment = (tolerance, start, stop);
            return Ok(());
        }
        if let Some((w, _)) = self.me_parts() {
            w.stop_time = stop;
        }
        let call = "fmi2SetupExperiment";
        let setup = self.f2(call)?.setup_experiment;
        let s = remote_or_local!(self, call, Request::SetupExperiment { tolerance, start, stop }, |l| {
            // SAFETY: `comp` is a live component of this library (owned by self).
            unsafe {
                (setup)(
                    l.comp,
                    tolerance.is_some() as c_int,
                    tolerance.unwrap_or(0.0),
                    start,
                    stop.is_some() as c_int,
                    stop.unwrap_or(0.0),
                )
            }
        });
        match s {
            Ok(s) => self.check(call, s, t),
            Err(r) => r.map(drop),
        }
    }

    /// A call without arguments (`fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`, `fmi2Terminate`).
    fn plain(&mut self, call: &'static str, req: Request, f: ffi::ComponentFn) -> Result<(), CallError> {
        let t = Instant::now();
        // SAFETY: live component.
        let s = remote_or_local!(self, call, req, |l| unsafe { f(l.comp) });
        match s {
            Ok(s) => self.check(call, s, t),
            Err(r) => r.map(drop),
        }
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<(), CallError> {
        if let Some(l) = self.l3() {
            let t = Instant::now();
            let s = l.enter_initialization_mode();
            return self.check("fmi3EnterInitializationMode", s, t);
        }
        let f = self.f2("fmi2EnterInitializationMode")?.enter_initialization_mode;
        self.plain("fmi2EnterInitializationMode", Request::EnterInitializationMode, f)
    }

    /// `fmi2ExitInitializationMode`; afterwards the instance counts as initialized.
    pub fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        if let Some(l) = self.l3() {
            let t = Instant::now();
            let s = l.exit_initialization_mode();
            self.check("fmi3ExitInitializationMode", s, t)?;
            self.initialized = true;
            return Ok(());
        }
        let f = self.f2("fmi2ExitInitializationMode")?.exit_initialization_mode;
        self.plain("fmi2ExitInitializationMode", Request::ExitInitializationMode, f)?;
        self.initialized = true;
        let t = self.time;
        if let Some((w, mut ctx)) = self.me_parts() {
            return w.initialize(&mut ctx, t);
        }
        Ok(())
    }

    /// Whether the instance left initialization mode (and so may be terminated).
    pub fn is_initialized(&self) -> bool {
        self.initialized
    }

    /// `fmi2Terminate` (only after initialization, by the FMI 2.0 state machine).
    pub fn terminate(&mut self) -> Result<(), CallError> {
        if let Some(l) = self.l3() {
            let t = Instant::now();
            let s = l.terminate();
            return self.check("fmi3Terminate", s, t);
        }
        let f = self.f2("fmi2Terminate")?.terminate;
        self.plain("fmi2Terminate", Request::Terminate, f)
    }

    /// `fmi2GetReal` of `vrs` into `out` (same length).
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        let t = Instant::now();
        if let Some(l) = self.l3() {
            let s = l.get_real(vrs, out);
            return self.check("fmi3GetFloat64", s, t);
        }
        let call = "fmi2GetReal";
        let f = self.f2(call)?.get_real;
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let s = remote_or_local!(self, call, Request::GetReal(Cow::Borrowed(vrs)), |l| unsafe {
            f(l.comp, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        });
        match s {
            Ok(s) => self.check(call, s, t),
            Err(r) => match r? {
                Payload::Reals(v) if v.len() == out.len() => {
                    out.copy_from_slice(&v);
                    Ok(())
                }
                _ => Err(self.unexpected(call)),
            },
        }
    }

    /// `fmi2GetInteger` of `vrs` into `out` (same length).
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        let t = Instant::now();
        if let Some(l) = self.l3() {
            let s = l.get_integer(vrs, out);
            return self.check("fmi3GetInt32", s, t);
        }
        let call = "fmi2GetInteger";
        let f = self.f2(call)?.get_integer;
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let s = remote_or_local!(self, call, Request::GetInteger(Cow::Borrowed(vrs)), |l| unsafe {
            f(l.comp, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        });
        match s {
            Ok(s) => self.check(call, s, t),
            Err(r) => match r? {
                Payload::Integers(v) if v.len() == out.len() => {
                    out.copy_from_slice(&v);
                    Ok(())
                }
                _ => Err(self.unexpected(call)),
            },
        }
    }

    /// `fmi2GetBoolean`; any nonzero `fmi2Boolean` is `true`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        let call = "fmi2GetBoolean";
        if let Some(l) = self.l3() {
            let t = Instant::now();
            let s = l.get_boolean(vrs, out);
            return self.check("fmi3GetBoolean", s, t);
        }
        let f = self.f2(call)?.get_boolean;
        if let Backend::Remote(r) = &mut self.backend {
            let p = r.call(&Request::GetBoolean(Cow::Borrowed(vrs)), call, &self.name, self.time, &mut self.stats)?;
            return match p {
                Payload::Booleans(v) if v.len() == out.len() => {
                    out.copy_from_slice(&v);
                    Ok(())
                }
                _ => Err(self.unexpected(call)),
            };
        }
        let comp = self.local_comp();
        let mut raw: Vec<ffi::fmi2Boolean> = vec![ffi::FMI2_FALSE; vrs.len()];
        let t = Instant::now();
        // SAFETY: live component; `vrs` and `raw` have `vrs.len()` elements.
        let s = unsafe { f(comp, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr()) };
        for (o, r) in out.iter_mut().zip(&raw) {
            *o = *r != ffi::FMI2_FALSE;
        }
        self.check(call, s, t)
    }

    /// `fmi2GetString`, copied out at once (the FMU's strings are valid only
    /// until its next call, FMI 2.0.4 section 2.1.7); a NULL string is empty.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        let call = "fmi2GetString";
        if let Some(l) = self.l3() {
            let t = Instant::now();
            let s = l.get_string(vrs, out);
            return self.check("fmi3GetString", s, t);
        }
        let f = self.f2(call)?.get_string;
        if let Backend::Remote(r) = &mut self.backend {
            let p = r.call(&Request::GetString(Cow::Borrowed(vrs)), call, &self.name, self.time, &mut self.stats)?;
            return match p {
                Payload::Strings(v) if v.len() == out.len() => {
                    for (o, s) in out.iter_mut().zip(v) {
                        *o = s;
                    }
                    Ok(())
                }
                _ => Err(self.unexpected(call)),
            };
        }
        let comp = self.local_comp();
        let mut ptrs: Vec<ffi::fmi2String> = vec![std::ptr::null(); vrs.len()];
        let t = Instant::now();
        // SAFETY: live component; `vrs` and `ptrs` have `vrs.len()` elements.
        let s = unsafe { f(comp, vrs.as_ptr(), vrs.len(), ptrs.as_mut_ptr()) };
        if s == ffi::FMI2_OK || s == ffi::FMI2_WARNING {
            for (o, &p) in out.iter_mut().zip(&ptrs) {
                o.clear();
                if !p.is_null() {
                    // SAFETY: the FMU returned NUL-terminated strings, valid until its next call.
                    o.push_str(&unsafe { CStr::from_ptr(p) }.to_string_lossy());
                }
            }
        }
        self.check(call, s, t)
    }

    /// `fmi2SetReal` of `vrs` to `values` (same length).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        let t = Instant::now();
        if let Some(l) = self.l3() {
            let s = l.set_real(vrs, values);
            return self.check("fmi3SetFloat64", s, t);
        }
        let call = "fmi2SetReal";
        let f = self.f2(call)?.set_real;
        let req = Request::SetReal(Cow::Borrowed(vrs), Cow::Borrowed(values));
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let s = remote_or_local!(self, call, req, |l| unsafe {
            f(l.comp, vrs.as_ptr(), vrs.len(), values.as_ptr())
        });
        match s {
            Ok(s) => self.check(call, s, t),
            Err(r) => r.map(drop),
        }
    }

    /// `fmi2SetInteger` of `vrs` to `values` (same length).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        let t = Instant::now();
        if let Some(l) = self.l3() {
            let s = l.set_integer(vrs, values);
            return self.check("fmi3SetInt32", s, t);
        }
        let call = "fmi2SetInteger";
        let f = self.f2(call)?.set_integer;
        let req = Request::SetInteger(Cow::Borrowed(vrs), Cow::Borrowed(values));
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let s = remote_or_local!(self, call, req, |l| unsafe {
            f(l.comp, vrs.as_ptr(), vrs.len(), values.as_ptr())
        });
        match s {
            Ok(s) => self.check(call, s, t),
            Err(r) => r.map(drop),
        }
    }

    /// `fmi2SetBoolean` of `vrs` to `values` (same length).
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        let call = "fmi2SetBoolean";
        if let Some(l) = self.l3() {
            let t = Instant::now();
            let s = l.set_boolean(vrs, values);
            return self.check("fmi3SetBoolean", s, t);
        }
        let f = self.f2(call)?.set_boolean;
        let req = Request::SetBoolean(Cow::Borrowed(vrs), Cow::Borrowed(values));
        let v: Vec<c_int> = values.iter().map(|&b| b as c_int).collect();
        let t = Instant::now();
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let s = remote_or_local!(self, call, req, |l| unsafe {
            f(l.comp, vrs.as_ptr(), vrs.len(), v.as_ptr())
        });
        match s {
            Ok(s) => self.check(call, s, t),
            Err(r) => r.map(drop),
        }
    }

    /// `fmi2SetString` of `vrs` to `values` (same length; NUL characters removed).
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        let call = "fmi2SetString";
        if let Some(l) = self.l3() {
            let t = Instant::now();
            let s = l.set_string(vrs, values);
            return self.check("fmi3SetString", s, t);
        }
        let f = self.f2(call)?.set_string;
        if let Backend::Remote(r) = &mut self.backend {
            let req = Request::SetString(Cow::Borrowed(vrs), values.iter().map(|s| Cow::Borrowed(*s)).collect());
            return r.call(&req, call, &self.name, self.time, &mut self.stats).map(drop);
        }
        let owned: Vec<CString> = values
            .iter()
            .map(|s| CString::new(s.replace('\0', "")).unwrap_or_default())
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        let comp = self.local_comp();
        let t = Instant::now();
        // SAFETY: live component; the C strings outlive the call (FMI copies them).
        let s = unsafe { f(comp, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) };
        self.check(call, s, t)
    }

    /// `fmi2SetRealInputDerivatives` for derivative `order` of each input.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), CallError> {
        assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        if let Some(l) = self.l3() {
            // FMI 3.0 has no such call: the derivatives are kept for the intermediate
            // updates of the next step (counted as `fmi3IntermediateUpdate`).
            let t = Instant::now();
            let s = l.set_real_input_derivatives(vrs, orders, values);
            return self.check("fmi3IntermediateUpdate", s, t);
        }
        let call = "fmi2SetRealInputDerivatives";
        if let Some((w, _)) = self.me_parts() {
            w.set_input_derivatives(vrs, orders, values);
            return Ok(());
        }
        let Some(f) = self.f2(call)?.set_real_input_derivatives else {
            return Err(self.not_provided(call));
        };
        let t = Instant::now();
        let req = Request::SetRealInputDerivatives(Cow::Borrowed(vrs), Cow::Borrowed(orders), Cow::Borrowed(values));
        // SAFETY: live component; all slices have `vrs.len()` elements.
        let s = remote_or_local!(self, call, req, |l| unsafe {
            f(l.comp, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_ptr())
        });
        match s {
            Ok(s) => self.check(call, s, t),
            Err(r) => r.map(drop),
        }
    }

    /// `fmi2GetDirectionalDerivative`: `out = J[unknowns, knowns] * seed`.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), CallError> {
        assert!(seed.len() == knowns.len() && out.len() == unknowns.len());
        let call = "fmi2GetDirectionalDerivative";
        if let Some(l) = self.l3() {
            let t = Instant::now();
            let s = l.directional_derivative(unknowns, knowns, seed, out);
            return self.check("fmi3GetDirectionalDerivative", s, t);
        }
        let Some(f) = self.f2(call)?.get_directional_derivative else {
            return Err(self.not_provided(call));
        };
        let t = Instant::now();
        let req = Request::DirectionalDerivative(Cow::Borrowed(unknowns), Cow::Borrowed(knowns), Cow::Borrowed(seed));
        // SAFETY: live component; slice lengths as passed.
        let s = remote_or_local!(self, call, req, |l| unsafe {
            f(
                l.comp,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                out.as_mut_ptr(),
            )
        });
        match s {
            Ok(s) => self.check(call, s, t),
            Err(r) => match r? {
                Payload::Reals(v) if v.len() == out.len() => {
                    out.copy_from_slice(&v);
                    Ok(())
                }
                _ => Err(self.unexpected(call)),
            },
        }
    }

    fn not_provided(&self, call: &'static str) -> CallError {
        CallError {
            instance: self.name.clone(),
            call,
            status: FailStatus::Error,
            time: self.time,
            messages: vec![format!("{call} is not exported by {}", self.fmu.label())],
        }
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = false)`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), CallError> {
        self.time = t;
        let start = Instant::now();
        if let Some(l) = self.l3() {
            let s = l.do_step(t, h);
            return self.check("fmi3DoStep", s, start);
        }
        if let Some((w, mut ctx)) = self.me_parts() {
            return w.do_step(&mut ctx, t, h);
        }
        let call = "fmi2DoStep";
        let Some(f) = self.f2(call)?.do_step else {
            return Err(self.not_provided(call));
        };
        // SAFETY: live component.
        let s = remote_or_local!(self, call, Request::DoStep { t, h }, |l| unsafe {
            f(l.comp, t, h, ffi::FMI2_FALSE)
        });
        match s {
            Ok(s) => self.check(call, s, start),
            Err(r) => r.map(drop),
        }
    }

    /// After a discarded step: did the slave ask to terminate (`fmi2Terminated`)?
    pub fn terminated(&mut self) -> bool {
        match &mut self.backend {
            Backend::Remote(r) => matches!(
                r.call(&Request::Terminated, "fmi2GetBooleanStatus", &self.name, self.time, &mut self.stats),
                Ok(Payload::Flag(true))
            ),
            Backend::Local3(l) => l.terminate_requested(),
            Backend::Local(l) if l.me.is_some() => l.me.as_ref().is_some_and(|w| w.terminated()),
            Backend::Local(l) => {
                let Some(get_boolean_status) = self.fmu.fns2().and_then(|f| f.get_boolean_status) else {
                    return false;
                };
                let mut b: ffi::fmi2Boolean = ffi::FMI2_FALSE;
                let t = Instant::now();
                // SAFETY: live component; `b` is a valid out-pointer.
                let s = unsafe { get_boolean_status(l.comp, ffi::FMI2_TERMINATED, &mut b) };
                self.stats.record("fmi2GetBooleanStatus", t.elapsed());
                s == ffi::FMI2_OK && b == ffi::FMI2_TRUE
            }
        }
    }

    /// Whether this instance can save and restore its state.
    pub fn can_roll_back(&self) -> bool {
        match &self.backend {
            Backend::Local(l) if l.me.is_some() => self.fmu.me_can_roll_back(),
            _ => self.fmu.can_roll_back(),
        }
    }

    /// A model-exchange instance's wrapper and what its calls need, or `None`.
    fn me_parts(&mut self) -> Option<(&mut MeUnit, Ctx<'_>)> {
        match &mut self.backend {
            Backend::Local(Local { comp, sink, me: Some(w), .. }) => {
                Some((&mut **w, Ctx { comp: *comp, sink, stats: &mut self.stats, name: &self.name }))
            }
            _ => None,
        }
    }

    /// The integrator's counters of a model-exchange unit (steps, right-hand sides, events).
    pub fn me_stats(&self) -> Option<crate::me::Stats> {
        match &self.backend {
            Backend::Local(Local { me: Some(w), .. }) => Some(w.stats),
            _ => None,
        }
    }

    /// Save the current state into `slot` (reusing the slot's FMU state; an
    /// isolated unit's states stay in its host).
    pub fn save_state(&mut self, slot: usize) -> Result<(), CallError> {
        let call = "fmi2GetFMUstate";
        if let Some(l) = self.l3() {
            let t = Instant::now();
            let s = l.save_state(slot);
            return self.check("fmi3GetFMUState", s, t);
        }
        let Some(f) = self.f2(call)?.get_fmu_state else {
            return Err(self.not_provided(call));
        };
        let t = Instant::now();
        let s = match &mut self.backend {
            Backend::Remote(r) => {
                let slot = u32::try_from(slot).unwrap_or(u32::MAX);
                return r.call(&Request::SaveState(slot), call, &self.name, self.time, &mut self.stats).map(drop);
            }
            Backend::Local3(_) => ffi::FMI2_ERROR,
            Backend::Local(l) => {
                while l.states.len() <= slot {
                    l.states.push(std::ptr::null_mut());
                }
                if let Some(w) = &mut l.me {
                    w.save(slot);
                }
                // SAFETY: live component; the slot holds NULL or a state this component gave us
                // (FMI 2.0 sec. 2.1.8: a non-NULL pointer is updated in place).
                unsafe { f(l.comp, &mut l.states[slot]) }
            }
        };
        self.check(call, s, t)
    }

    /// Restore the state saved in `slot`.
    pub fn restore_state(&mut self, slot: usize) -> Result<(), CallError> {
        let call = "fmi2SetFMUstate";
        if let Some(l) = self.l3() {
            let t = Instant::now();
            let s = l.restore_state(slot);
            return self.check("fmi3SetFMUState", s, t);
        }
        let Some(f) = self.f2(call)?.set_fmu_state else {
            return Err(self.not_provided(call));
        };
        let t = Instant::now();
        let s = match &mut self.backend {
            Backend::Remote(r) => {
                let slot = u32::try_from(slot).unwrap_or(u32::MAX);
                return r.call(&Request::RestoreState(slot), call, &self.name, self.time, &mut self.stats).map(drop);
            }
            Backend::Local3(_) => ffi::FMI2_ERROR,
            Backend::Local(l) => {
                let state = l.states.get(slot).copied().unwrap_or(std::ptr::null_mut());
                if state.is_null() || l.me.as_mut().is_some_and(|w| !w.restore(slot)) {
                    return Err(self.not_provided("fmi2SetFMUstate (no state saved)"));
                }
                // SAFETY: live component; `state` was created by fmi2GetFMUstate of this component.
                unsafe { f(l.comp, state) }
            }
        };
        self.check(call, s, t)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // A remote instance is freed by its host when its pipe closes (`Remote`'s `Drop`).
        // An FMI 3.0 instance frees its states and itself (`Local3`'s `Drop`).
        let Backend::Local(l) = &mut self.backend else {
            return;
        };
        let Some(fns) = self.fmu.fns2() else {
            return;
        };
        if let Some(free) = fns.free_fmu_state {
            for st in &mut l.states {
                if !st.is_null() {
                    // SAFETY: the state belongs to this live component and is freed once.
                    unsafe { free(l.comp, st) };
                    *st = std::ptr::null_mut();
                }
            }
        }
        // SAFETY: `comp` came from fmi2Instantiate and is freed exactly once; the
        // callbacks and the sink are dropped after this call (fields drop after `drop`).
        unsafe { (fns.free_instance)(l.comp) };
    }
}
