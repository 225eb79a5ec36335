//! The safe owning wrapper of one FMU instance, and what every backend shares.
//!
//! [`Instance`] is what the algorithm holds: a thin owner of the
//! [`Unit`] that runs the FMU (chosen per unit by [`Instance::for_unit`]:
//! FMI 2.0 co-simulation, FMI 3.0 co-simulation or the model-exchange
//! adapter (either version) in this process, [`super::local2`], [`super::local3`],
//! [`super::me`]; or any of them in a `cosim-host` child process for an
//! isolated unit, [`super::remote`]), with the unit's name, the communication
//! time and the call counts every call needs ([`Site`]).
//!
//! Here too: the failure of a call ([`CallError`], [`FailStatus`]), the one
//! place where an in-process status becomes a `Result` ([`checked`]:
//! `fmi2OK`/`fmi2Warning` are `Ok`, `fmi2Discard`/`fmi2Error`/`fmi2Fatal`/`fmi2Pending`
//! are a [`CallError`] carrying the unit, the call, the time and the unit's last
//! log messages), the log sink and the C logger's entry point, and the call
//! counts. A remote call whose host dies or hangs past `timeout_s` fails with
//! [`FailStatus::Crashed`] or [`FailStatus::TimedOut`] like any failed call.
//!
//! Architecture invariant: `unsafe` only in the logger's FFI entry point, with a
//! `// SAFETY:` comment; no call is made in a state the FMI 2.0 state machine forbids
//! (the algorithm drives the order; see `crate::algorithm`).

use super::ffi;
use super::import::Fmu;
use super::local2::Local2;
use super::local3::Local3;
use super::me::MeSettings;
use super::remote::Remote;
use super::md::VarRef;
use super::unit::{Site, StepOptions, Unit};
use std::borrow::Cow;
use std::ffi::CStr;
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
///
/// Every call is counted. Its time is measured according to [`CallStats::timing`]:
/// reading the clock twice costs about 60 ns here (a KVM guest's vDSO
/// `clock_gettime`), which at the inline-4's 145 calls per macro-step attempt
/// was 8 us of every 120 us attempt. The master times every call outside its
/// macro steps and in its first [`TIMED_ATTEMPT_EVERY`] attempts (where the
/// one-off costs fall: tables filled at the first call), and after those one
/// attempt in [`TIMED_ATTEMPT_EVERY`] as a sample ([`crate::algorithm`]). A
/// function's time is the time of its calls timed in full plus, for its calls
/// not timed, its sampled calls' mean (or, before any sample, its timed calls'
/// mean): every call of a sampled attempt is timed, so no pattern of calls
/// inside an attempt can alias with the sampling.
#[derive(Clone, Debug, Default)]
pub struct CallStats {
    /// One row per FMI function, in the order of their first call. A short list
    /// scanned by pointer (the names are literals) beats a map keyed by string:
    /// this is on the path of every FMU call.
    per_function: Vec<FunctionStats>,
    /// How the calls made now are timed (counted they always are).
    pub timing: Timing,
}

/// How [`CallStats`] times the calls made now.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Timing {
    /// Every call timed, its time counted once.
    #[default]
    Every,
    /// Every call timed as a sample: its mean stands for the calls not timed.
    Sample,
    /// Calls counted, not timed.
    Off,
}

/// The master times every call of its first attempts and then one attempt in
/// this many (all calls outside the attempts are timed): see [`CallStats`].
pub const TIMED_ATTEMPT_EVERY: u64 = 8;

#[derive(Clone, Debug)]
struct FunctionStats {
    name: &'static str,
    calls: u64,
    /// Calls timed in full ([`Timing::Every`]) and their time.
    every: (u64, Duration),
    /// Sampled calls ([`Timing::Sample`]) and their time.
    sampled: (u64, Duration),
}

impl FunctionStats {
    /// The time of all calls (s): those timed, and for the others the sampled
    /// calls' mean (the fully timed calls' before any sample).
    fn time_s(&self) -> f64 {
        let mean = |(n, t): (u64, Duration)| if n == 0 { None } else { Some(t.as_secs_f64() / n as f64) };
        let untimed = self.calls - self.every.0 - self.sampled.0;
        let per_untimed = mean(self.sampled).or(mean(self.every)).unwrap_or(0.0);
        self.every.1.as_secs_f64() + self.sampled.1.as_secs_f64() + untimed as f64 * per_untimed
    }
}

impl CallStats {
    /// The start of a call to be timed: now unless [`CallStats::timing`] is off.
    pub fn clock(&self) -> Option<Instant> {
        (self.timing != Timing::Off).then(Instant::now)
    }
    /// Count one call of `call` that took `elapsed` (`None`: not timed), timed
    /// as [`CallStats::timing`] says.
    pub fn record(&mut self, call: &'static str, elapsed: Option<Duration>) {
        let timing = self.timing;
        // By pointer first (the literal of a call site is one address), then by
        // text (one name may be several literals): a scan by text alone compares
        // the strings of every row before the match.
        let found = match self.per_function.iter().position(|f| std::ptr::eq(f.name, call)) {
            Some(k) => Some(k),
            None => self.per_function.iter().position(|f| f.name == call),
        };
        let row = match found {
            Some(k) => &mut self.per_function[k],
            None => {
                self.per_function.push(FunctionStats { name: call, calls: 0, every: (0, Duration::ZERO), sampled: (0, Duration::ZERO) });
                self.per_function.last_mut().expect("just pushed")
            }
        };
        row.calls += 1;
        if let Some(e) = elapsed {
            let slot = if timing == Timing::Sample { &mut row.sampled } else { &mut row.every };
            slot.0 += 1;
            slot.1 += e;
        }
    }
    /// Count one call of `call` that started at `started` (from [`CallStats::clock`]) and ends now.
    pub fn record_since(&mut self, call: &'static str, started: Option<Instant>) {
        self.record(call, started.map(|t| t.elapsed()));
    }
    /// Time spent inside the FMU's functions, all of them (s; estimated, see [`CallStats`]).
    pub fn time_s(&self) -> f64 {
        self.per_function.iter().map(FunctionStats::time_s).sum()
    }
    /// How many of the calls of `call` were timed (`None`: never made).
    pub fn timed(&self, call: &str) -> Option<u64> {
        self.per_function.iter().find(|f| f.name == call).map(|f| f.every.0 + f.sampled.0)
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
        self.per_function.iter().map(|f| (f.name, f.time_s())).collect()
    }
}

impl LogSink {
    /// A sink for the instance `instance`; `echo`: every message to stderr (else warnings and errors).
    pub(super) fn new(instance: &str, echo: bool) -> LogSink {
        LogSink { instance: instance.into(), echo, recent: Mutex::new(Vec::new()) }
    }

    /// Take the messages logged since the last call of this function.
    pub(super) fn take_recent(&self) -> Vec<LogMessage> {
        self.recent.lock().map(|mut m| std::mem::take(&mut *m)).unwrap_or_default()
    }
}

/// The one place where an `fmi2Status` (or `fmi3Status`: the same codes for
/// OK, Warning, Discard, Error and Fatal) of an in-process call becomes a
/// `Result`: the call is counted in `s`, and a failure carries what the unit
/// logged (`sink`).
pub(super) fn checked(s: &mut Site, call: &'static str, status: ffi::fmi2Status, started: Option<Instant>, sink: &LogSink) -> Result<(), CallError> {
    s.stats.record_since(call, started);
    match FailStatus::of(status) {
        None => Ok(()),
        Some(fail) => Err(failed(s, call, fail, sink)),
    }
}

/// The failure `status` of `call` with what the unit logged (`sink`), for a
/// call made and counted already, or one that is the master's verdict on
/// what the call returned (a stop request in an FMI 3.0 event iteration).
pub(super) fn failed(s: &Site, call: &'static str, status: FailStatus, sink: &LogSink) -> CallError {
    let messages = sink.take_recent().into_iter().map(|m| m.message).collect();
    CallError { instance: s.name.into(), call, status, time: s.time, messages }
}

/// A call the FMU's library does not export.
pub(super) fn not_provided(s: &Site, call: &'static str, fmu: &Fmu) -> CallError {
    CallError {
        instance: s.name.into(),
        call,
        status: FailStatus::Error,
        time: s.time,
        messages: vec![format!("{call} is not exported by {}", fmu.label())],
    }
}

/// Why an in-process unit of `fmu` cannot be made: its library is not loaded
/// here (only opened, as for an isolated unit), or it is not of `version`.
pub(super) fn not_loaded(fmu: &Fmu, version: &str) -> String {
    if fmu.is_loaded() {
        format!("{} is not an FMI {version} FMU", fmu.label())
    } else {
        format!("the library of {} is not loaded in this process (opened for an isolated unit)", fmu.label())
    }
}

/// One instance of an FMU: a thin owner of the [`Unit`] that runs it (in this
/// process or in a host process) and of the context of its calls.
pub struct Instance {
    /// The instance name from the scenario (`[[unit]] name`).
    pub name: String,
    /// The FMU it is an instance of (for an isolated unit only its description:
    /// its library is loaded in the host, never here).
    pub fmu: Arc<Fmu>,
    unit: Box<dyn Unit>,
    /// The communication time of the last call, for error context.
    pub time: f64,
    /// Call counts and time spent in the FMU (for an isolated unit: the round
    /// trip to its host, the pipes included).
    pub stats: CallStats,
    /// Whether initialization mode was left successfully (only then may the
    /// instance be terminated: FMI 2.0 state machine).
    initialized: bool,
}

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

/// The variables of a get or set: [`VarRef`]s as the algorithm holds them
/// (borrowed, no copy), or plain value references of scalars (`u32`, as a
/// test or a tool that knows only FMI 2.0 writes them; copied).
pub trait Refs {
    /// The references.
    fn refs(&self) -> Cow<'_, [VarRef]>;
}

impl Refs for [VarRef] {
    fn refs(&self) -> Cow<'_, [VarRef]> {
        Cow::Borrowed(self)
    }
}

impl<const N: usize> Refs for [VarRef; N] {
    fn refs(&self) -> Cow<'_, [VarRef]> {
        Cow::Borrowed(self)
    }
}

impl Refs for Vec<VarRef> {
    fn refs(&self) -> Cow<'_, [VarRef]> {
        Cow::Borrowed(self)
    }
}

impl Refs for [u32] {
    fn refs(&self) -> Cow<'_, [VarRef]> {
        Cow::Owned(self.iter().map(|&vr| VarRef::scalar(vr)).collect())
    }
}

impl<const N: usize> Refs for [u32; N] {
    fn refs(&self) -> Cow<'_, [VarRef]> {
        self[..].refs()
    }
}

impl Refs for Vec<u32> {
    fn refs(&self) -> Cow<'_, [VarRef]> {
        self[..].refs()
    }
}

/// Forward a call to the unit with this instance's context.
macro_rules! forward {
    ($self:ident . $method:ident ( $($arg:expr),* )) => {{
        let mut site = Site { name: &$self.name, time: $self.time, stats: &mut $self.stats };
        $self.unit.$method(&mut site $(, $arg)*)
    }};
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
        Instance::for_unit_with(p, StepOptions::default(), echo_log, host)
    }

    /// As [`Instance::for_unit_hosted`], an FMI 3.0 co-simulation unit with
    /// `options` (event mode, early return; [`check_step_options`] says whether its FMU allows them).
    pub fn for_unit_with(p: &crate::system::UnitPlan, options: StepOptions, echo_log: bool, host: Option<&std::path::Path>) -> Result<Instance, InstantiateError> {
        if let Err(why) = check_step_options(&p.fmu, p.model_exchange.is_some(), options) {
            return Err(InstantiateError { fmu: p.fmu.source.display().to_string(), instance: p.name.clone(), messages: vec![why] });
        }
        if p.isolate {
            let timeout = p.timeout_s.and_then(|t| Duration::try_from_secs_f64(t).ok());
            Instance::isolated_with(p.fmu.clone(), &p.name, echo_log, timeout, p.model_exchange, options, host)
        } else {
            let unit = local_unit_with(p.fmu.clone(), &p.name, echo_log, p.model_exchange, options).map_err(|messages| InstantiateError {
                fmu: p.fmu.source.display().to_string(),
                instance: p.name.clone(),
                messages,
            })?;
            Ok(Instance::owning(p.fmu.clone(), &p.name, unit))
        }
    }

    /// Instantiate in a `cosim-host` child process (a co-simulation unit, or
    /// with `me` a model-exchange unit integrated there); every call then
    /// fails cleanly if the host dies, or takes longer than `timeout`. Only
    /// the host loads the FMU's library.
    pub fn isolated(fmu: Arc<Fmu>, name: &str, echo_log: bool, timeout: Option<Duration>, me: Option<MeSettings>, host: Option<&std::path::Path>) -> Result<Instance, InstantiateError> {
        Instance::isolated_with(fmu, name, echo_log, timeout, me, StepOptions::default(), host)
    }

    /// As [`Instance::isolated`], an FMI 3.0 co-simulation unit with `options`.
    fn isolated_with(
        fmu: Arc<Fmu>,
        name: &str,
        echo_log: bool,
        timeout: Option<Duration>,
        me: Option<MeSettings>,
        options: StepOptions,
        host: Option<&std::path::Path>,
    ) -> Result<Instance, InstantiateError> {
        let remote = Remote::spawn(&fmu, name, echo_log, timeout, me, options, host).map_err(|messages| InstantiateError {
            fmu: fmu.source.display().to_string(),
            instance: name.into(),
            messages,
        })?;
        Ok(Instance::owning(fmu, name, Box::new(remote)))
    }

    fn owning(fmu: Arc<Fmu>, name: &str, unit: Box<dyn Unit>) -> Instance {
        Instance { name: name.into(), fmu, unit, time: 0.0, stats: CallStats::default(), initialized: false }
    }

    /// Whether this instance runs in a host process.
    pub fn is_isolated(&self) -> bool {
        self.unit.host_pid().is_some()
    }

    /// The host process id of an isolated instance.
    pub fn host_pid(&self) -> Option<u32> {
        self.unit.host_pid()
    }

    /// `fmi2Instantiate` a co-simulation slave named `name` in this process.
    pub fn new(fmu: Arc<Fmu>, name: &str, echo_log: bool) -> Result<Instance, InstantiateError> {
        Instance::new_local(fmu, name, echo_log, None)
    }

    /// Instantiate in this process: a co-simulation slave (FMI 2.0 or 3.0), or
    /// with `me` a model-exchange instance (FMI 2.0 or 3.0) that this master integrates
    /// with those settings.
    pub fn new_local(fmu: Arc<Fmu>, name: &str, echo_log: bool, me: Option<MeSettings>) -> Result<Instance, InstantiateError> {
        let unit = local_unit(fmu.clone(), name, echo_log, me).map_err(|messages| InstantiateError {
            fmu: fmu.source.display().to_string(),
            instance: name.into(),
            messages,
        })?;
        Ok(Instance::owning(fmu, name, unit))
    }

    /// Take the messages logged since the last call of this function.
    pub fn take_recent(&self) -> Vec<LogMessage> {
        self.unit.take_recent()
    }

    /// `fmi2SetupExperiment`: the relative `tolerance` if the unit should use one, `start` and the optional `stop` time, s.
    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<(), CallError> {
        self.time = start;
        forward!(self.setup_experiment(tolerance, start, stop))
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<(), CallError> {
        forward!(self.enter_initialization_mode())
    }

    /// `fmi2ExitInitializationMode`; afterwards the instance counts as initialized.
    pub fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        forward!(self.exit_initialization_mode())?;
        self.initialized = true;
        Ok(())
    }

    /// Whether the instance left initialization mode (and so may be terminated).
    pub fn is_initialized(&self) -> bool {
        self.initialized
    }

    /// `fmi2Terminate` (only after initialization, by the FMI 2.0 state machine).
    pub fn terminate(&mut self) -> Result<(), CallError> {
        forward!(self.terminate())
    }

    /// `fmi2GetReal` of `vrs` into `out` (same length).
    pub fn get_real(&mut self, vrs: &(impl Refs + ?Sized), out: &mut [f64]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), out.len());
        forward!(self.get_real(&vrs, out))
    }

    /// `fmi2GetInteger` of `vrs` into `out` (same length).
    pub fn get_integer(&mut self, vrs: &(impl Refs + ?Sized), out: &mut [i32]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), out.len());
        forward!(self.get_integer(&vrs, out))
    }

    /// `fmi2GetBoolean`; any nonzero `fmi2Boolean` is `true`.
    pub fn get_boolean(&mut self, vrs: &(impl Refs + ?Sized), out: &mut [bool]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), out.len());
        forward!(self.get_boolean(&vrs, out))
    }

    /// `fmi2GetString`, copied out at once (the FMU's strings are valid only
    /// until its next call, FMI 2.0.4 section 2.1.7); a NULL string is empty.
    pub fn get_string(&mut self, vrs: &(impl Refs + ?Sized), out: &mut [String]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), out.len());
        forward!(self.get_string(&vrs, out))
    }

    /// `fmi2SetReal` of `vrs` to `values` (same length).
    pub fn set_real(&mut self, vrs: &(impl Refs + ?Sized), values: &[f64]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), values.len());
        forward!(self.set_real(&vrs, values))
    }

    /// `fmi2SetInteger` of `vrs` to `values` (same length).
    pub fn set_integer(&mut self, vrs: &(impl Refs + ?Sized), values: &[i32]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), values.len());
        forward!(self.set_integer(&vrs, values))
    }

    /// `fmi2SetBoolean` of `vrs` to `values` (same length).
    pub fn set_boolean(&mut self, vrs: &(impl Refs + ?Sized), values: &[bool]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), values.len());
        forward!(self.set_boolean(&vrs, values))
    }

    /// `fmi2SetString` of `vrs` to `values` (same length; NUL characters removed).
    pub fn set_string(&mut self, vrs: &(impl Refs + ?Sized), values: &[&str]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), values.len());
        forward!(self.set_string(&vrs, values))
    }

    /// `fmi3GetInt64` / `fmi3GetUInt32` of `vrs` into `out` (same length).
    pub fn get_int64(&mut self, vrs: &(impl Refs + ?Sized), out: &mut [i64]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), out.len());
        forward!(self.get_int64(&vrs, out))
    }

    /// `fmi3GetUInt64` of `vrs` into `out` (same length).
    pub fn get_uint64(&mut self, vrs: &(impl Refs + ?Sized), out: &mut [u64]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), out.len());
        forward!(self.get_uint64(&vrs, out))
    }

    /// `fmi3GetBinary` of `vrs` into `out` (same length), copied out at once.
    pub fn get_binary(&mut self, vrs: &(impl Refs + ?Sized), out: &mut [Vec<u8>]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), out.len());
        forward!(self.get_binary(&vrs, out))
    }

    /// `fmi3SetInt64` / `fmi3SetUInt32` of `vrs` to `values` (same length).
    pub fn set_int64(&mut self, vrs: &(impl Refs + ?Sized), values: &[i64]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), values.len());
        forward!(self.set_int64(&vrs, values))
    }

    /// `fmi3SetUInt64` of `vrs` to `values` (same length).
    pub fn set_uint64(&mut self, vrs: &(impl Refs + ?Sized), values: &[u64]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), values.len());
        forward!(self.set_uint64(&vrs, values))
    }

    /// `fmi3SetBinary` of `vrs` to `values` (same length).
    pub fn set_binary(&mut self, vrs: &(impl Refs + ?Sized), values: &[&[u8]]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert_eq!(vrs.len(), values.len());
        forward!(self.set_binary(&vrs, values))
    }

    /// `fmi2SetRealInputDerivatives` for derivative `order` of each input.
    pub fn set_real_input_derivatives(&mut self, vrs: &(impl Refs + ?Sized), orders: &[i32], values: &[f64]) -> Result<(), CallError> {
        let vrs = vrs.refs();
        assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        forward!(self.set_real_input_derivatives(&vrs, orders, values))
    }

    /// `fmi2GetDirectionalDerivative`: `out = J[unknowns, knowns] * seed`.
    pub fn directional_derivative(&mut self, unknowns: &(impl Refs + ?Sized), knowns: &(impl Refs + ?Sized), seed: &[f64], out: &mut [f64]) -> Result<(), CallError> {
        let (unknowns, knowns) = (unknowns.refs(), knowns.refs());
        assert!(seed.len() == knowns.len() && out.len() == unknowns.len());
        forward!(self.directional_derivative(&unknowns, &knowns, seed, out))
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = false)`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), CallError> {
        self.time = t;
        forward!(self.do_step(t, h))
    }

    /// After a discarded step: did the slave ask to terminate (`fmi2Terminated`)?
    pub fn terminated(&mut self) -> bool {
        forward!(self.terminated())
    }

    /// After a successful [`Instance::do_step`]: the time it returned early
    /// at (an FMI 3.0 unit with `early_return`), `None` when it completed the step.
    pub fn early_return(&self) -> Option<f64> {
        self.unit.early_return()
    }

    /// Whether this instance can save and restore its state.
    pub fn can_roll_back(&self) -> bool {
        self.unit.can_roll_back()
    }

    /// The integrator's counters of a model-exchange unit in this process (steps, right-hand sides, events).
    pub fn me_stats(&self) -> Option<crate::me::Stats> {
        self.unit.me_stats()
    }

    /// Save the current state into `slot` (reusing the slot's FMU state; an
    /// isolated unit's states stay in its host).
    pub fn save_state(&mut self, slot: usize) -> Result<(), CallError> {
        forward!(self.save_state(slot))
    }

    /// Restore the state saved in `slot`.
    pub fn restore_state(&mut self, slot: usize) -> Result<(), CallError> {
        forward!(self.restore_state(slot))
    }
}

/// The in-process unit of `fmu`: FMI 3.0 co-simulation, FMI 2.0
/// co-simulation, or with `me` the model-exchange adapter over an FMI 2.0
/// instance. `Err`: what the instantiation error says. The host of an isolated
/// unit makes its unit here too.
pub(super) fn local_unit(fmu: Arc<Fmu>, name: &str, echo_log: bool, me: Option<MeSettings>) -> Result<Box<dyn Unit>, Vec<String>> {
    local_unit_with(fmu, name, echo_log, me, StepOptions::default())
}

/// As [`local_unit`], an FMI 3.0 co-simulation unit with `options` (checked
/// by [`check_step_options`]: another kind of unit refuses any).
pub(super) fn local_unit_with(fmu: Arc<Fmu>, name: &str, echo_log: bool, me: Option<MeSettings>, options: StepOptions) -> Result<Box<dyn Unit>, Vec<String>> {
    check_step_options(&fmu, me.is_some(), options).map_err(|why| vec![why])?;
    let sink = LogSink::new(name, echo_log);
    match me {
        Some(settings) => super::me::instantiate(fmu, name, sink, settings),
        None if fmu.md.is_fmi3() => Ok(Box::new(Local3::instantiate_with(&fmu, name, sink, false, options)?)),
        None => Ok(Box::new(Local2::instantiate(fmu, name, sink, ffi::FMI2_COSIMULATION)?)),
    }
}

/// Whether a unit of `fmu` (a model-exchange unit with `model_exchange`) can
/// be run with `options`, from its description: event mode needs FMI 3.0
/// co-simulation with `hasEventMode="true"`; early return FMI 3.0
/// co-simulation with `mightReturnEarlyFromDoStep` or
/// `canReturnEarlyAfterIntermediateUpdate` (an FMU declaring neither never
/// returns early, so asking for it is a mistake). `Err`: why not, naming the
/// scenario key and the FMU.
pub fn check_step_options(fmu: &Fmu, model_exchange: bool, options: StepOptions) -> Result<(), String> {
    let asked = [("event_mode", options.event_mode), ("early_return", options.early_return)];
    let Some((key, _)) = asked.iter().find(|(_, on)| *on) else {
        return Ok(());
    };
    let cs = match &fmu.md.schema {
        super::md::Schema::Fmi3(d) if !model_exchange => d.co_simulation.as_ref(),
        _ => None,
    };
    let Some(cs) = cs else {
        let kind = if model_exchange { "a model-exchange unit (its events are the master's integrator's)" } else { "not an FMI 3.0 co-simulation unit" };
        return Err(format!("{key} = true: {} is {kind}; event mode and early return are FMI 3.0 co-simulation's", fmu.label()));
    };
    if options.event_mode && !cs.has_event_mode {
        return Err(format!("event_mode = true: {} does not declare hasEventMode=\"true\" in <CoSimulation>", fmu.label()));
    }
    if options.early_return && !(cs.might_return_early_from_do_step || cs.can_return_early_after_intermediate_update) {
        return Err(format!(
            "early_return = true: {} declares neither mightReturnEarlyFromDoStep nor canReturnEarlyAfterIntermediateUpdate in <CoSimulation> (it never returns early)",
            fmu.label()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_functions_time_is_its_timed_calls_and_the_samples_mean_for_the_rest() {
        // Hand arithmetic: fmi2DoStep timed in full twice (a 20 ms first call: a
        // table filled once, and 1 ms), then 6 calls of which 2 sampled (3 ms,
        // 5 ms: mean 4 ms) and 4 not timed: 21 + 8 + 4 x 4 = 45 ms. The one-off
        // 20 ms is counted once, not scaled. fmi2GetReal: one call timed in full
        // (1 ms) and 3 not timed, no sample: the full calls' mean stands, 4 ms.
        let mut st = CallStats::default();
        st.record("fmi2DoStep", Some(Duration::from_millis(20)));
        st.record("fmi2DoStep", Some(Duration::from_millis(1)));
        st.record("fmi2GetReal", Some(Duration::from_millis(1)));
        st.timing = Timing::Sample;
        st.record("fmi2DoStep", Some(Duration::from_millis(3)));
        st.timing = Timing::Off;
        for _ in 0..2 {
            st.record("fmi2DoStep", None);
        }
        st.timing = Timing::Sample;
        st.record("fmi2DoStep", Some(Duration::from_millis(5)));
        st.timing = Timing::Off;
        for _ in 0..2 {
            st.record("fmi2DoStep", None);
        }
        for _ in 0..3 {
            st.record("fmi2GetReal", None);
        }
        assert_eq!((st.count("fmi2DoStep"), st.timed("fmi2DoStep")), (Some(8), Some(4)));
        assert!((st.times_s()["fmi2DoStep"] - 0.045).abs() < 1e-12, "{:?}", st.times_s());
        assert!((st.times_s()["fmi2GetReal"] - 0.004).abs() < 1e-12, "{:?}", st.times_s());
        assert!((st.time_s() - 0.049).abs() < 1e-12, "{}", st.time_s());
        // A function never timed has no time to estimate (0, not NaN).
        st.record("fmi2SetReal", None);
        assert_eq!(st.times_s()["fmi2SetReal"], 0.0);
    }

    #[test]
    fn the_clock_runs_only_while_timing_is_on() {
        let mut st = CallStats::default();
        assert!(st.timing == Timing::Every && st.clock().is_some(), "timing is on by default");
        st.timing = Timing::Sample;
        assert!(st.clock().is_some());
        st.timing = Timing::Off;
        assert!(st.clock().is_none());
    }
}
