//! The in-process FMI 2.0 backend of a [`Unit`]: one FMI 2.0 instance of an
//! FMU's library loaded in this process, and every `fmi2*` call the master
//! makes on it. Created as `fmi2CoSimulation` it is a co-simulation unit; created
//! as `fmi2ModelExchange` it is the FMU under the model-exchange adapter
//! (`super::me2::Model2`), which uses its component and its typed get/set.
//!
//! It owns the component pointer, a boxed callback struct and a boxed log sink
//! (so their addresses never move while the FMU holds them) and the FMU states
//! it saved; `Drop` frees the states, then the instance. Every status becomes a
//! `Result` through [`super::instance::checked`].
//!
//! Architecture invariant: `unsafe` only in the FFI calls, each with a
//! `// SAFETY:` comment; never panics on what an FMU returns.

use super::ffi;
use super::import::{Fmi2Functions, Fmu};
use super::instance::{checked, not_loaded, not_provided, CallError, LogMessage, LogSink};
use super::md::VarRef;
use super::unit::{Site, Unit};
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::sync::Arc;
use std::time::Instant;

/// One FMI 2.0 instance in this process.
pub(super) struct Local2 {
    pub(super) comp: ffi::fmi2Component,
    pub(super) fns: Fmi2Functions,
    _callbacks: Box<ffi::fmi2CallbackFunctions>,
    pub(super) sink: Box<LogSink>,
    states: Vec<ffi::fmi2FMUstate>,
    /// The value references of the call being made ([`scalars`]; kept, so that
    /// a get or set allocates nothing once it has grown to the longest call).
    vrs: Vec<u32>,
    /// The knowns of a directional derivative, likewise.
    knowns: Vec<u32>,
    /// The `fmi2Boolean`s of a `fmi2GetBoolean`, likewise.
    booleans: Vec<ffi::fmi2Boolean>,
    /// The FMU (its library stays loaded while the instance lives).
    fmu: Arc<Fmu>,
}

// SAFETY: FMI 2.0 allows an instance to be called from any thread as long as
// calls to one instance are not concurrent; every call takes `&mut self`.
unsafe impl Send for Local2 {}

impl Local2 {
    /// `fmi2Instantiate` as `fmu_type` (`fmi2CoSimulation` or `fmi2ModelExchange`);
    /// on failure, what the FMU logged.
    pub(super) fn instantiate(fmu: Arc<Fmu>, name: &str, sink: LogSink, fmu_type: ffi::fmi2Type) -> Result<Local2, Vec<String>> {
        let Some(fns) = fmu.fns2().copied() else {
            return Err(vec![not_loaded(&fmu, "2.0")]);
        };
        let sink = Box::new(sink);
        let callbacks = Box::new(ffi::fmi2CallbackFunctions {
            logger: Some(ffi::cosim_fmi2_logger),
            allocate_memory: Some(ffi::cosim_fmi2_calloc),
            free_memory: Some(ffi::cosim_fmi2_free),
            step_finished: None,
            component_environment: &*sink as *const LogSink as *mut c_void,
        });
        let cname = CString::new(name).map_err(|_| vec!["instance name contains NUL".to_string()])?;
        let guid = CString::new(fmu.md.guid.as_str()).map_err(|_| vec!["GUID contains NUL".to_string()])?;
        let uri = CString::new(fmu.resource_uri()).map_err(|_| vec!["path contains NUL".to_string()])?;
        // SAFETY: all strings are NUL-terminated and outlive the call; the callback
        // struct is boxed and owned by the returned Local2, so it stays valid for
        // the whole life of the component, as FMI 2.0 sec. 2.1.5 requires.
        let comp = unsafe {
            (fns.instantiate)(cname.as_ptr(), fmu_type, guid.as_ptr(), uri.as_ptr(), &*callbacks, ffi::FMI2_FALSE, ffi::FMI2_TRUE)
        };
        if comp.is_null() {
            let mut msgs: Vec<String> = sink.recent.lock().map(|m| m.iter().map(|m| m.message.clone()).collect()).unwrap_or_default();
            msgs.insert(0, "it returned NULL".into());
            return Err(msgs);
        }
        Ok(Local2 { comp, fns, _callbacks: callbacks, sink, states: Vec::new(), vrs: Vec::new(), knowns: Vec::new(), booleans: Vec::new(), fmu })
    }

    fn check(&self, s: &mut Site, call: &'static str, status: ffi::fmi2Status, started: Option<Instant>) -> Result<(), CallError> {
        checked(s, call, status, started, &self.sink)
    }

    /// A call without arguments (`fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`, `fmi2Terminate`).
    fn plain(&mut self, s: &mut Site, call: &'static str, f: ffi::ComponentFn) -> Result<(), CallError> {
        let t = s.stats.clock();
        // SAFETY: live component.
        let st = unsafe { f(self.comp) };
        self.check(s, call, st, t)
    }

    /// The FMU this is an instance of.
    pub(super) fn fmu(&self) -> &Fmu {
        &self.fmu
    }

    /// Whether a model-exchange instance can save and restore its state.
    pub(super) fn me_can_roll_back(&self) -> bool {
        self.fmu.me_can_roll_back()
    }

    /// `fmi2SetFMUstate` of the state in `slot`; `Err` without a state there.
    pub(super) fn set_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError> {
        let call = "fmi2SetFMUstate";
        let Some(f) = self.fns.set_fmu_state else {
            return Err(not_provided(s, call, &self.fmu));
        };
        let state = self.states.get(slot).copied().unwrap_or(std::ptr::null_mut());
        if state.is_null() {
            return Err(not_provided(s, "fmi2SetFMUstate (no state saved)", &self.fmu));
        }
        let t = s.stats.clock();
        // SAFETY: live component; `state` was created by fmi2GetFMUstate of this component.
        let st = unsafe { f(self.comp, state) };
        self.check(s, call, st, t)
    }
}

/// The FMU's value references of `refs` into `buf` (cleared first; it keeps
/// its capacity, so no call allocates once `buf` has grown). An FMI 2.0 unit
/// has no arrays: an element is refused without calling the FMU, naming it
/// (only a bug in the master or a wrong request to a host gets here).
fn scalars(buf: &mut Vec<u32>, s: &Site, call: &'static str, refs: &[VarRef]) -> Result<(), CallError> {
    buf.clear();
    for r in refs {
        if r.element.is_some() {
            return Err(refused(s, call, format!("{r} is an array element; an FMI 2.0 unit has no arrays")));
        }
        buf.push(r.vr);
    }
    Ok(())
}

/// A call of a type FMI 2.0 has not, refused without calling the FMU (the
/// master's view of an FMI 2.0 FMU has no variable of such a type, so only a
/// bug in the master gets here).
fn fmi3_only(s: &Site, call: &'static str, types: &str) -> CallError {
    refused(s, call, format!("an FMI 2.0 unit has no {types} variables ({call} is FMI 3.0's)"))
}

/// A call refused without calling the FMU, for the reason `message`.
fn refused(s: &Site, call: &'static str, message: String) -> CallError {
    CallError { instance: s.name.into(), call, status: super::instance::FailStatus::Error, time: s.time, messages: vec![message] }
}

impl Unit for Local2 {
    fn setup_experiment(&mut self, s: &mut Site, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<(), CallError> {
        let t = s.stats.clock();
        // SAFETY: live component; plain values.
        let st = unsafe {
            (self.fns.setup_experiment)(
                self.comp,
                tolerance.is_some() as c_int,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as c_int,
                stop.unwrap_or(0.0),
            )
        };
        self.check(s, "fmi2SetupExperiment", st, t)
    }

    fn enter_initialization_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.plain(s, "fmi2EnterInitializationMode", self.fns.enter_initialization_mode)
    }

    fn exit_initialization_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.plain(s, "fmi2ExitInitializationMode", self.fns.exit_initialization_mode)
    }

    fn terminate(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.plain(s, "fmi2Terminate", self.fns.terminate)
    }

    fn get_real(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        scalars(&mut self.vrs, s, "fmi2GetReal", vrs)?;
        let t = s.stats.clock();
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let st = unsafe { (self.fns.get_real)(self.comp, self.vrs.as_ptr(), self.vrs.len(), out.as_mut_ptr()) };
        self.check(s, "fmi2GetReal", st, t)
    }

    fn get_integer(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [i32]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        scalars(&mut self.vrs, s, "fmi2GetInteger", vrs)?;
        let t = s.stats.clock();
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let st = unsafe { (self.fns.get_integer)(self.comp, self.vrs.as_ptr(), self.vrs.len(), out.as_mut_ptr()) };
        self.check(s, "fmi2GetInteger", st, t)
    }

    fn get_boolean(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [bool]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        scalars(&mut self.vrs, s, "fmi2GetBoolean", vrs)?;
        let raw = &mut self.booleans;
        raw.clear();
        raw.resize(vrs.len(), ffi::FMI2_FALSE);
        let t = s.stats.clock();
        // SAFETY: live component; `vrs` and `raw` have `vrs.len()` elements.
        let st = unsafe { (self.fns.get_boolean)(self.comp, self.vrs.as_ptr(), self.vrs.len(), raw.as_mut_ptr()) };
        for (o, r) in out.iter_mut().zip(raw.iter()) {
            *o = *r != ffi::FMI2_FALSE;
        }
        self.check(s, "fmi2GetBoolean", st, t)
    }

    fn get_string(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [String]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len());
        scalars(&mut self.vrs, s, "fmi2GetString", vrs)?;
        let mut ptrs: Vec<ffi::fmi2String> = vec![std::ptr::null(); vrs.len()];
        let t = s.stats.clock();
        // SAFETY: live component; `vrs` and `ptrs` have `vrs.len()` elements.
        let st = unsafe { (self.fns.get_string)(self.comp, self.vrs.as_ptr(), self.vrs.len(), ptrs.as_mut_ptr()) };
        if st == ffi::FMI2_OK || st == ffi::FMI2_WARNING {
            for (o, &p) in out.iter_mut().zip(&ptrs) {
                o.clear();
                if !p.is_null() {
                    // SAFETY: the FMU returned NUL-terminated strings, valid until its next call.
                    o.push_str(&unsafe { CStr::from_ptr(p) }.to_string_lossy());
                }
            }
        }
        self.check(s, "fmi2GetString", st, t)
    }

    fn set_real(&mut self, s: &mut Site, vrs: &[VarRef], values: &[f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        scalars(&mut self.vrs, s, "fmi2SetReal", vrs)?;
        let t = s.stats.clock();
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let st = unsafe { (self.fns.set_real)(self.comp, self.vrs.as_ptr(), self.vrs.len(), values.as_ptr()) };
        self.check(s, "fmi2SetReal", st, t)
    }

    fn set_integer(&mut self, s: &mut Site, vrs: &[VarRef], values: &[i32]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        scalars(&mut self.vrs, s, "fmi2SetInteger", vrs)?;
        let t = s.stats.clock();
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let st = unsafe { (self.fns.set_integer)(self.comp, self.vrs.as_ptr(), self.vrs.len(), values.as_ptr()) };
        self.check(s, "fmi2SetInteger", st, t)
    }

    fn set_boolean(&mut self, s: &mut Site, vrs: &[VarRef], values: &[bool]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        scalars(&mut self.vrs, s, "fmi2SetBoolean", vrs)?;
        let v = &mut self.booleans;
        v.clear();
        v.extend(values.iter().map(|&b| b as ffi::fmi2Boolean));
        let t = s.stats.clock();
        // SAFETY: live component; both slices have `vrs.len()` elements.
        let st = unsafe { (self.fns.set_boolean)(self.comp, self.vrs.as_ptr(), self.vrs.len(), v.as_ptr()) };
        self.check(s, "fmi2SetBoolean", st, t)
    }

    fn get_int64(&mut self, s: &mut Site, _vrs: &[VarRef], _out: &mut [i64]) -> Result<(), CallError> {
        Err(fmi3_only(s, "fmi3GetInt64", "Int64 or UInt32"))
    }
    fn get_uint64(&mut self, s: &mut Site, _vrs: &[VarRef], _out: &mut [u64]) -> Result<(), CallError> {
        Err(fmi3_only(s, "fmi3GetUInt64", "UInt64"))
    }
    fn get_binary(&mut self, s: &mut Site, _vrs: &[VarRef], _out: &mut [Vec<u8>]) -> Result<(), CallError> {
        Err(fmi3_only(s, "fmi3GetBinary", "Binary"))
    }
    fn set_int64(&mut self, s: &mut Site, _vrs: &[VarRef], _values: &[i64]) -> Result<(), CallError> {
        Err(fmi3_only(s, "fmi3SetInt64", "Int64 or UInt32"))
    }
    fn set_uint64(&mut self, s: &mut Site, _vrs: &[VarRef], _values: &[u64]) -> Result<(), CallError> {
        Err(fmi3_only(s, "fmi3SetUInt64", "UInt64"))
    }
    fn set_binary(&mut self, s: &mut Site, _vrs: &[VarRef], _values: &[&[u8]]) -> Result<(), CallError> {
        Err(fmi3_only(s, "fmi3SetBinary", "Binary"))
    }
    fn set_string(&mut self, s: &mut Site, vrs: &[VarRef], values: &[&str]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len());
        scalars(&mut self.vrs, s, "fmi2SetString", vrs)?;
        let owned: Vec<CString> = values.iter().map(|s| CString::new(s.replace('\0', "")).unwrap_or_default()).collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        let t = s.stats.clock();
        // SAFETY: live component; the C strings outlive the call (FMI copies them).
        let st = unsafe { (self.fns.set_string)(self.comp, self.vrs.as_ptr(), self.vrs.len(), ptrs.as_ptr()) };
        self.check(s, "fmi2SetString", st, t)
    }

    fn set_real_input_derivatives(&mut self, s: &mut Site, vrs: &[VarRef], orders: &[i32], values: &[f64]) -> Result<(), CallError> {
        assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        scalars(&mut self.vrs, s, "fmi2SetRealInputDerivatives", vrs)?;
        let call = "fmi2SetRealInputDerivatives";
        let Some(f) = self.fns.set_real_input_derivatives else {
            return Err(not_provided(s, call, &self.fmu));
        };
        let t = s.stats.clock();
        // SAFETY: live component; all slices have `vrs.len()` elements.
        let st = unsafe { f(self.comp, self.vrs.as_ptr(), self.vrs.len(), orders.as_ptr(), values.as_ptr()) };
        self.check(s, call, st, t)
    }

    fn directional_derivative(&mut self, s: &mut Site, unknowns: &[VarRef], knowns: &[VarRef], seed: &[f64], out: &mut [f64]) -> Result<(), CallError> {
        assert!(seed.len() == knowns.len() && out.len() == unknowns.len());
        let call = "fmi2GetDirectionalDerivative";
        let Some(f) = self.fns.get_directional_derivative else {
            return Err(not_provided(s, call, &self.fmu));
        };
        scalars(&mut self.vrs, s, call, unknowns)?;
        scalars(&mut self.knowns, s, call, knowns)?;
        let t = s.stats.clock();
        // SAFETY: live component; slice lengths as passed.
        let st = unsafe { f(self.comp, self.vrs.as_ptr(), self.vrs.len(), self.knowns.as_ptr(), self.knowns.len(), seed.as_ptr(), out.as_mut_ptr()) };
        self.check(s, call, st, t)
    }

    fn do_step(&mut self, s: &mut Site, t: f64, h: f64) -> Result<(), CallError> {
        let call = "fmi2DoStep";
        let Some(f) = self.fns.do_step else {
            return Err(not_provided(s, call, &self.fmu));
        };
        let start = s.stats.clock();
        // SAFETY: live component.
        let st = unsafe { f(self.comp, t, h, ffi::FMI2_FALSE) };
        self.check(s, call, st, start)
    }

    fn terminated(&mut self, s: &mut Site) -> bool {
        let Some(get_boolean_status) = self.fns.get_boolean_status else {
            return false;
        };
        let mut b: ffi::fmi2Boolean = ffi::FMI2_FALSE;
        let t = s.stats.clock();
        // SAFETY: live component; `b` is a valid out-pointer.
        let st = unsafe { get_boolean_status(self.comp, ffi::FMI2_TERMINATED, &mut b) };
        s.stats.record_since("fmi2GetBooleanStatus", t);
        st == ffi::FMI2_OK && b == ffi::FMI2_TRUE
    }

    fn save_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError> {
        let call = "fmi2GetFMUstate";
        let Some(f) = self.fns.get_fmu_state else {
            return Err(not_provided(s, call, &self.fmu));
        };
        while self.states.len() <= slot {
            self.states.push(std::ptr::null_mut());
        }
        let t = s.stats.clock();
        // SAFETY: live component; the slot holds NULL or a state this component gave us
        // (FMI 2.0 sec. 2.1.8: a non-NULL pointer is updated in place).
        let st = unsafe { f(self.comp, &mut self.states[slot]) };
        self.check(s, call, st, t)
    }

    fn restore_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError> {
        self.set_state(s, slot)
    }

    fn free_states(&mut self) {
        let Some(free) = self.fns.free_fmu_state else {
            return;
        };
        for st in &mut self.states {
            if !st.is_null() {
                // SAFETY: the state belongs to this live component and is freed once.
                unsafe { free(self.comp, st) };
                *st = std::ptr::null_mut();
            }
        }
    }

    fn can_roll_back(&self) -> bool {
        self.fmu.can_roll_back()
    }

    fn take_recent(&self) -> Vec<LogMessage> {
        self.sink.take_recent()
    }
}

impl Drop for Local2 {
    fn drop(&mut self) {
        self.free_states();
        // SAFETY: `comp` came from fmi2Instantiate and is freed exactly once; the
        // callbacks and the sink are dropped after this call (fields drop after `drop`).
        unsafe { (self.fns.free_instance)(self.comp) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::instance::CallStats;

    #[test]
    fn scalars_are_passed_as_their_value_references_and_an_element_is_refused() {
        let mut stats = CallStats::default();
        let site = Site { name: "u", time: 0.5, stats: &mut stats };
        // FMI 2.0 value references are per type: the same number twice is kept twice.
        let mut buf = vec![99, 98, 97, 96];
        scalars(&mut buf, &site, "fmi2GetReal", &[VarRef::scalar(7), VarRef::scalar(0), VarRef::scalar(7)]).unwrap();
        assert_eq!(buf, [7, 0, 7]);
        let e = scalars(&mut buf, &site, "fmi2SetReal", &[VarRef::scalar(1), VarRef { vr: 4, element: Some(2) }]).unwrap_err();
        assert_eq!((e.instance.as_str(), e.call, e.time), ("u", "fmi2SetReal", 0.5));
        assert_eq!(e.messages, ["vr 4 [2] is an array element; an FMI 2.0 unit has no arrays"]);
    }
}
