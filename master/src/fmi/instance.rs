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
//! Architecture invariant: `unsafe` only in this module's FFI calls, each with
//! a `// SAFETY:` comment; no call is made in a state the FMI 2.0 state machine forbids
//! (the algorithm drives the order; see `crate::algorithm`).

use super::ffi;
use super::import::Fmu;
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The FMI status of a failed call. Doc texts quote FMI 2.0.4, section 2.1.3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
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
}

/// A failed FMI call.
#[derive(Clone, Debug, thiserror::Error, serde::Serialize)]
#[error("{instance}: {call} returned {status:?} at t = {time} s{}", fmt_messages(.messages))]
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

fn fmt_messages(m: &[String]) -> String {
    if m.is_empty() {
        String::new()
    } else {
        format!(": {}", m.join(" | "))
    }
}

/// One message an FMU logged.
#[derive(Clone, Debug, serde::Serialize)]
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
    recent: Mutex<Vec<LogMessage>>,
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
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct CallStats {
    /// Calls per FMI function name.
    pub counts: std::collections::BTreeMap<&'static str, u64>,
    #[serde(skip)]
    /// Time spent inside the FMU's functions.
    pub time: Duration,
    /// [`CallStats::time`] in seconds, filled in at the end of a run for the summary.
    pub time_s: f64,
}

/// One instance of an FMU.
pub struct Instance {
    /// The instance name from the scenario (`[[unit]] name`).
    pub name: String,
    /// The FMU it is an instance of.
    pub fmu: Arc<Fmu>,
    comp: ffi::fmi2Component,
    _callbacks: Box<ffi::fmi2CallbackFunctions>,
    sink: Box<LogSink>,
    states: Vec<ffi::fmi2FMUstate>,
    /// The communication time of the last call, for error context.
    pub time: f64,
    /// Call counts and time spent in the FMU.
    pub stats: CallStats,
    /// Whether initialization mode was left successfully (only then may the
    /// instance be terminated: FMI 2.0 state machine).
    initialized: bool,
}

// SAFETY: FMI 2.0 allows an instance to be called from any thread as long as
// calls to one instance are not concurrent; `Instance` methods take `&mut self`,
// so that is guaranteed by the borrow checker.
unsafe impl Send for Instance {}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Instance({})", self.name)
    }
}

/// Why `fmi2Instantiate` failed.
#[derive(Debug, thiserror::Error)]
#[error("{fmu}: fmi2Instantiate of `{instance}` failed (returned NULL){}", fmt_messages(.messages))]
pub struct InstantiateError {
    /// The FMU, as the scenario named it.
    pub fmu: String,
    /// The instance name.
    pub instance: String,
    /// What the FMU logged before returning NULL.
    pub messages: Vec<String>,
}

impl Instance {
    /// `fmi2Instantiate` a co-simulation slave named `name`.
    pub fn new(fmu: Arc<Fmu>, name: &str, echo_log: bool) -> Result<Instance, InstantiateError> {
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
            (fmu.fns.instantiate)(
                cname.as_ptr(),
                ffi::FMI2_COSIMULATION,
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                ffi::FMI2_FALSE,
                ffi::FMI2_TRUE,
            )
        };
        if comp.is_null() {
            let msgs = sink
                .recent
                .lock()
                .map(|m| m.iter().map(|m| m.message.clone()).collect())
                .unwrap_or_default();
            return Err(fail(msgs));
        }
        Ok(Instance {
            name: name.into(),
            fmu,
            comp,
            _callbacks: callbacks,
            sink,
            states: Vec::new(),
            time: 0.0,
            stats: CallStats::default(),
            initialized: false,
        })
    }

    /// Take the messages logged since the last call of this function.
    pub fn take_recent(&self) -> Vec<LogMessage> {
        self.sink
            .recent
            .lock()
            .map(|mut m| std::mem::take(&mut *m))
            .unwrap_or_default()
    }

    /// The one place where an `fmi2Status` becomes a `Result`.
    fn check(
        &mut self,
        call: &'static str,
        status: ffi::fmi2Status,
        started: Instant,
    ) -> Result<(), CallError> {
        self.stats.time += started.elapsed();
        *self.stats.counts.entry(call).or_insert(0) += 1;
        let fail = match status {
            ffi::FMI2_OK | ffi::FMI2_WARNING => return Ok(()),
            ffi::FMI2_DISCARD => FailStatus::Discard,
            ffi::FMI2_ERROR => FailStatus::Error,
            ffi::FMI2_FATAL => FailStatus::Fatal,
            ffi::FMI2_PENDING => FailStatus::Pending,
            other => FailStatus::Unknown(other),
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

    /// `fmi2SetupExperiment`: the relative `tolerance` if the unit should use one, `start` and the optional `stop` time, s.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), CallError> {
        let t = Instant::now();
        self.time = start;
        // SAFETY: `comp` is a live component of this library (owned by self).
        let s = unsafe {
            (self.fmu.fns.setup_experiment)(
                self.comp,
                tolerance.is_some() as c_int,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as c_int,
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", s, t)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<(), CallError> {
        let t = Instant::now();
        // SAFETY: live component.
        let s = unsafe { (self.fmu.fns.enter_initialization_mode)(self.comp) };
        self.check("fmi2EnterInitializationMode", s, t)
    }

    /// `fmi2ExitInitializationMode`; afterwards the instance counts as initialized.
    pub fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        let t = Instant::now();
        // SAFETY: live component.
        let s = unsafe { (self.fmu.fns.exit_initialization_mode)(self.comp) };
        self.check("fmi2ExitInitializationMode", s, t)?;
        self.initialized = true;
        Ok(())
    }

    /// Whether the instance left initialization mode (and so may be terminated).
    pub fn is_initialized(&self) -> bool {
        self.initialized
    }

    /// `fmi2Terminate` (only after initialization, by the FMI 2.0 state machine).
    pub fn terminate(&mut self) -> Result<(), CallError> {
        let t = Instant::now();
        // SAFETY: live component.
        let s = unsafe { (self.fmu.fns.terminate)(self.comp) };
        self.check("fmi2Terminate", s, t)
    }

    /// `fmi2GetReal` of `vrs` into `out` (same length).
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        let t = Instant::now();
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let s = unsafe {
            (self.fmu.fns.get_real)(self.comp, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        self.check("fmi2GetReal", s, t)
    }

    /// `fmi2GetInteger` of `vrs` into `out` (same length).
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        let t = Instant::now();
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let s = unsafe {
            (self.fmu.fns.get_integer)(self.comp, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        self.check("fmi2GetInteger", s, t)
    }

    /// `fmi2GetBoolean`; any nonzero `fmi2Boolean` is `true`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        let mut raw: Vec<ffi::fmi2Boolean> = vec![ffi::FMI2_FALSE; vrs.len()];
        let t = Instant::now();
        // SAFETY: live component; `vrs` and `raw` have `vrs.len()` elements.
        let s = unsafe {
            (self.fmu.fns.get_boolean)(self.comp, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr())
        };
        for (o, r) in out.iter_mut().zip(&raw) {
            *o = *r != ffi::FMI2_FALSE;
        }
        self.check("fmi2GetBoolean", s, t)
    }

    /// `fmi2GetString`, copied out at once (the FMU's strings are valid only
    /// until its next call, FMI 2.0.4 section 2.1.7); a NULL string is empty.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        let mut ptrs: Vec<ffi::fmi2String> = vec![std::ptr::null(); vrs.len()];
        let t = Instant::now();
        // SAFETY: live component; `vrs` and `ptrs` have `vrs.len()` elements.
        let s = unsafe {
            (self.fmu.fns.get_string)(self.comp, vrs.as_ptr(), vrs.len(), ptrs.as_mut_ptr())
        };
        if s == ffi::FMI2_OK || s == ffi::FMI2_WARNING {
            for (o, &p) in out.iter_mut().zip(&ptrs) {
                o.clear();
                if !p.is_null() {
                    // SAFETY: the FMU returned NUL-terminated strings, valid until its next call.
                    o.push_str(&unsafe { CStr::from_ptr(p) }.to_string_lossy());
                }
            }
        }
        self.check("fmi2GetString", s, t)
    }

    /// `fmi2SetReal` of `vrs` to `values` (same length).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        let t = Instant::now();
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let s =
            unsafe { (self.fmu.fns.set_real)(self.comp, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetReal", s, t)
    }

    /// `fmi2SetInteger` of `vrs` to `values` (same length).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        let t = Instant::now();
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let s = unsafe {
            (self.fmu.fns.set_integer)(self.comp, vrs.as_ptr(), vrs.len(), values.as_ptr())
        };
        self.check("fmi2SetInteger", s, t)
    }

    /// `fmi2SetBoolean` of `vrs` to `values` (same length).
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        let v: Vec<c_int> = values.iter().map(|&b| b as c_int).collect();
        let t = Instant::now();
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let s =
            unsafe { (self.fmu.fns.set_boolean)(self.comp, vrs.as_ptr(), vrs.len(), v.as_ptr()) };
        self.check("fmi2SetBoolean", s, t)
    }

    /// `fmi2SetString` of `vrs` to `values` (same length; NUL characters removed).
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        let owned: Vec<CString> = values
            .iter()
            .map(|s| CString::new(s.replace('\0', "")).unwrap_or_default())
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        let t = Instant::now();
        // SAFETY: live component; the C strings outlive the call (FMI copies them).
        let s =
            unsafe { (self.fmu.fns.set_string)(self.comp, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) };
        self.check("fmi2SetString", s, t)
    }

    /// `fmi2SetRealInputDerivatives` for derivative `order` of each input.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), CallError> {
        assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        let Some(f) = self.fmu.fns.set_real_input_derivatives else {
            return Err(self.not_provided("fmi2SetRealInputDerivatives"));
        };
        let t = Instant::now();
        // SAFETY: live component; all slices have `vrs.len()` elements.
        let s = unsafe {
            f(
                self.comp,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_ptr(),
            )
        };
        self.check("fmi2SetRealInputDerivatives", s, t)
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
        let Some(f) = self.fmu.fns.get_directional_derivative else {
            return Err(self.not_provided("fmi2GetDirectionalDerivative"));
        };
        let t = Instant::now();
        // SAFETY: live component; slice lengths as passed.
        let s = unsafe {
            f(
                self.comp,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        self.check("fmi2GetDirectionalDerivative", s, t)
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
        // SAFETY: live component.
        let s = unsafe { (self.fmu.fns.do_step)(self.comp, t, h, ffi::FMI2_FALSE) };
        self.check("fmi2DoStep", s, start)
    }

    /// After a discarded step: did the slave ask to terminate (`fmi2Terminated`)?
    pub fn terminated(&mut self) -> bool {
        let mut b: ffi::fmi2Boolean = ffi::FMI2_FALSE;
        // SAFETY: live component; `b` is a valid out-pointer.
        let s =
            unsafe { (self.fmu.fns.get_boolean_status)(self.comp, ffi::FMI2_TERMINATED, &mut b) };
        s == ffi::FMI2_OK && b == ffi::FMI2_TRUE
    }

    /// Whether this instance can save and restore its state.
    pub fn can_roll_back(&self) -> bool {
        self.fmu.md.co_simulation.can_get_and_set_fmu_state
            && self.fmu.fns.get_fmu_state.is_some()
            && self.fmu.fns.set_fmu_state.is_some()
    }

    /// Save the current state into `slot` (reusing the slot's FMU state).
    pub fn save_state(&mut self, slot: usize) -> Result<(), CallError> {
        let Some(f) = self.fmu.fns.get_fmu_state else {
            return Err(self.not_provided("fmi2GetFMUstate"));
        };
        while self.states.len() <= slot {
            self.states.push(std::ptr::null_mut());
        }
        let t = Instant::now();
        // SAFETY: live component; the slot holds NULL or a state this component gave us
        // (FMI 2.0 sec. 2.1.8: a non-NULL pointer is updated in place).
        let s = unsafe { f(self.comp, &mut self.states[slot]) };
        self.check("fmi2GetFMUstate", s, t)
    }

    /// Restore the state saved in `slot`.
    pub fn restore_state(&mut self, slot: usize) -> Result<(), CallError> {
        let Some(f) = self.fmu.fns.set_fmu_state else {
            return Err(self.not_provided("fmi2SetFMUstate"));
        };
        let state = self
            .states
            .get(slot)
            .copied()
            .unwrap_or(std::ptr::null_mut());
        if state.is_null() {
            return Err(self.not_provided("fmi2SetFMUstate (no state saved)"));
        }
        let t = Instant::now();
        // SAFETY: live component; `state` was created by fmi2GetFMUstate of this component.
        let s = unsafe { f(self.comp, state) };
        self.check("fmi2SetFMUstate", s, t)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if let Some(free) = self.fmu.fns.free_fmu_state {
            for st in &mut self.states {
                if !st.is_null() {
                    // SAFETY: the state belongs to this live component and is freed once.
                    unsafe { free(self.comp, st) };
                    *st = std::ptr::null_mut();
                }
            }
        }
        // SAFETY: `comp` came from fmi2Instantiate and is freed exactly once; the
        // callbacks and the sink are dropped after this call (fields drop after `drop`).
        unsafe { (self.fmu.fns.free_instance)(self.comp) };
    }
}
