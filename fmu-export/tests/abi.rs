//! The FMI 2.0 boundary under misuse: every call a master can make with bad
//! arguments, in the wrong state, or after a unit panicked returns a status
//! and a logged message, never undefined behaviour.
//!
//! A small demo unit (a first-order lag `dx/dt = (u - x)/tau`, exact
//! exponential step) is exported in this test binary and called through the
//! same generic functions the `extern "C"` shims call.

use fmu_export::abi::*;
use fmu_export::{declare_variables, real, Ctx, ModelSpec, StepOutcome, Store, Unit, UnitError};
use serde::{Deserialize, Serialize};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::Mutex;

declare_variables! {
    fn variables;
    U = real("u").input().start(1.0);
    TAU = real("tau").parameter().start(0.5).unit("s");
    GAIN = real("gain").tunable().start(1.0).min(0.0).max(10.0);
    PANIC_AT = real("panic_at").parameter().start(1e9).unit("s");
    LAZY = real("lazy_outputs").parameter().start(0.0).describe("1: do_step returns CompletedOutputsPending");
    DISCARD_H = real("discard_h").parameter().start(1e9).unit("s").describe("do_step discards steps longer than this");
    END_AT = real("end_at").parameter().start(1e9).unit("s").describe("do_step asks to terminate at a step end from this time on");
    WARN_ABOVE = real("warn_above").parameter().start(1e9).describe("do_step warns when x ends above this");
    X = real("x").output().no_feedthrough();
    Y = real("y").output();
    EVALS = real("evaluations").output().no_feedthrough().describe("compute_outputs calls so far");
    TUNINGS = real("tunings").output().no_feedthrough().describe("tunable_changed calls so far");
}

#[derive(Clone, Serialize, Deserialize)]
struct Lag {
    x: f64,
    tau: f64,
    panic_at: f64,
    lazy: bool,
    warn_above: f64,
    discard_h: f64,
    end_at: f64,
    gain: f64,
    evaluations: u32,
    tunings: u32,
}

impl Unit for Lag {
    fn spec() -> ModelSpec {
        ModelSpec::new("lag", "lag", "first-order lag", variables())
    }
    fn new(s: &Store, ctx: &mut Ctx) -> Result<Self, UnitError> {
        if s.real(TAU) <= 0.0 {
            return Err(UnitError::parameter("tau", s.real(TAU), "must be positive"));
        }
        ctx.info(format!("built with tau = {}, tolerance {:?}", s.real(TAU), ctx.tolerance));
        Ok(Lag { x: 0.0, tau: s.real(TAU), panic_at: s.real(PANIC_AT), lazy: s.real(LAZY) != 0.0, warn_above: s.real(WARN_ABOVE), discard_h: s.real(DISCARD_H), end_at: s.real(END_AT), gain: s.real(GAIN), evaluations: 0, tunings: 0 })
    }
    fn compute_outputs(&mut self, _: f64, s: &mut Store, _: &mut Ctx) -> Result<(), UnitError> {
        self.evaluations += 1;
        s.set_real(X, self.x);
        s.set_real(Y, self.gain * (self.x + s.real(U)));
        s.set_real(EVALS, self.evaluations as f64);
        s.set_real(TUNINGS, self.tunings as f64);
        Ok(())
    }
    fn tunable_changed(&mut self, s: &Store, _: &mut Ctx) -> Result<(), UnitError> {
        self.gain = s.real(GAIN);
        self.tunings += 1;
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64, s: &mut Store, ctx: &mut Ctx) -> Result<StepOutcome, UnitError> {
        if t >= self.panic_at {
            panic!("deliberate panic at t = {t}");
        }
        if h > self.discard_h {
            return Ok(StepOutcome::Discard(format!("h = {h} is longer than discard_h")));
        }
        // Exact solution for a held input: x(t+h) = u + (x - u) e^{-h/tau}.
        let u = s.real(U);
        self.x = u + (self.x - u) * (-h / self.tau).exp();
        if self.x > self.warn_above {
            ctx.warn(format!("x = {} ends above warn_above = {}", self.x, self.warn_above));
        }
        if t + h >= self.end_at {
            self.compute_outputs(t + h, s, ctx)?;
            return Ok(StepOutcome::Terminate(format!("end_at = {} reached", self.end_at)));
        }
        if self.lazy {
            return Ok(StepOutcome::CompletedOutputsPending);
        }
        self.compute_outputs(t + h, s, ctx)?;
        Ok(StepOutcome::Completed)
    }
}

fmu_export::export_fmu!(Lag);

static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// A non-variadic logger standing in for the C-variadic one (test only).
unsafe extern "C" fn capture(_env: *mut c_void, _name: *const c_char, status: c_int, _cat: *const c_char, msg: *const c_char) {
    // SAFETY: the FMU passes a NUL-terminated message.
    let m = unsafe { CStr::from_ptr(msg) }.to_string_lossy().into_owned();
    LOG.lock().unwrap().push(format!("[{status}] {m}"));
}

fn callbacks() -> Box<fmi2CallbackFunctions> {
    // SAFETY (test only): on x86_64 SysV and aarch64 Linux, calling a
    // non-variadic function through a variadic pointer with only the fixed
    // arguments is ABI-compatible; the FMU never passes variadic arguments.
    let logger: fmi2CallbackLogger = unsafe { std::mem::transmute(capture as unsafe extern "C" fn(_, _, _, _, _)) };
    Box::new(fmi2CallbackFunctions { logger: Some(logger), allocate_memory: None, free_memory: None, step_finished: None, component_environment: std::ptr::null_mut() })
}

fn logged(needle: &str) -> bool {
    LOG.lock().unwrap().iter().any(|l| l.contains(needle))
}

fn guid() -> CString {
    exported::<Lag>().guid_c.clone()
}

fn instantiate(name: &str) -> *mut c_void {
    let cb = Box::leak(callbacks());
    let n = CString::new(name).unwrap();
    // SAFETY: valid strings and callbacks.
    unsafe { fmi2_instantiate::<Lag>(n.as_ptr(), FMI2_COSIMULATION, guid().as_ptr(), std::ptr::null(), cb, 0, 0) }
}

fn initialized(name: &str) -> *mut c_void {
    let c = instantiate(name);
    assert!(!c.is_null());
    assert_eq!(fmi2_setup_experiment::<Lag>(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_OK);
    c
}

fn get(c: *mut c_void, vr: u32) -> (c_int, f64) {
    let mut v = f64::NAN;
    // SAFETY: one element each.
    let s = unsafe { fmi2_get_real::<Lag>(c, &vr, 1, &mut v) };
    (s, v)
}

fn set(c: *mut c_void, vr: u32, v: f64) -> c_int {
    // SAFETY: one element each.
    unsafe { fmi2_set_real::<Lag>(c, &vr, 1, &v) }
}

#[test]
fn instantiation_checks_guid_type_and_name() {
    let cb = callbacks();
    let n = CString::new("x").unwrap();
    let bad = CString::new("{not-the-guid}").unwrap();
    // SAFETY: valid pointers.
    unsafe {
        assert!(fmi2_instantiate::<Lag>(n.as_ptr(), FMI2_COSIMULATION, bad.as_ptr(), std::ptr::null(), &*cb, 0, 0).is_null());
        assert!(logged("does not match"));
        assert!(fmi2_instantiate::<Lag>(n.as_ptr(), 0, guid().as_ptr(), std::ptr::null(), &*cb, 0, 0).is_null());
        assert!(logged("co-simulation"));
        assert!(fmi2_instantiate::<Lag>(std::ptr::null(), FMI2_COSIMULATION, guid().as_ptr(), std::ptr::null(), &*cb, 0, 0).is_null());
        // No callbacks at all is survivable too.
        let c = fmi2_instantiate::<Lag>(n.as_ptr(), FMI2_COSIMULATION, guid().as_ptr(), std::ptr::null(), std::ptr::null(), 0, 0);
        assert!(!c.is_null());
        fmi2_free_instance::<Lag>(c);
    }
}

#[test]
fn bad_arguments_return_error_and_leave_the_instance_usable() {
    let c = initialized("args");
    let (s, _) = get(c, 99);
    assert_eq!(s, FMI2_ERROR);
    assert!(logged("unknown value reference 99"));
    // Null value array with n > 0.
    let vr = X.0;
    // SAFETY: deliberately null output pointer, checked by the ABI.
    assert_eq!(unsafe { fmi2_get_real::<Lag>(c, &vr, 1, std::ptr::null_mut()) }, FMI2_ERROR);
    // Wrong type: an Integer getter on a Real.
    let mut i: c_int = 0;
    // SAFETY: one element each.
    assert_eq!(unsafe { fmi2_get_integer::<Lag>(c, &vr, 1, &mut i) }, FMI2_ERROR);
    assert!(logged("a Real variable, not Integer"));
    // Setting an output, a fixed parameter after initialization, a NaN.
    assert_eq!(set(c, X.0, 1.0), FMI2_ERROR);
    assert!(logged("`x` is an output and cannot be set"));
    assert_eq!(set(c, TAU.0, 1.0), FMI2_ERROR);
    assert!(logged("fixed after initialization"));
    assert_eq!(set(c, U.0, f64::NAN), FMI2_ERROR);
    assert!(logged("`u` = NaN is not finite"));
    // A tunable parameter may change between steps.
    assert_eq!(set(c, GAIN.0, 2.0), FMI2_OK);
    // Still usable after all of that.
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.1, 1), FMI2_OK);
    fmi2_free_instance::<Lag>(c);
}

#[test]
fn calls_in_the_wrong_state_are_refused() {
    let c = instantiate("state");
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.1, 1), FMI2_ERROR);
    assert!(logged("fmi2DoStep is not allowed in state `instantiated`"));
    assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_ERROR);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_ERROR);
    assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_OK);
    // Wrong communication point, non-positive step.
    assert_eq!(fmi2_do_step::<Lag>(c, 0.5, 0.1, 1), FMI2_ERROR);
    assert!(logged("does not match the unit's time"));
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.0, 1), FMI2_ERROR);
    assert_eq!(fmi2_terminate::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.1, 1), FMI2_ERROR);
    fmi2_free_instance::<Lag>(c);
}

#[test]
fn non_physical_parameter_is_refused_at_initialization() {
    let c = instantiate("param");
    assert_eq!(set(c, TAU.0, -1.0), FMI2_OK);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_ERROR);
    assert!(logged("parameter `tau` = -1: must be positive"));
    fmi2_free_instance::<Lag>(c);
}

#[test]
fn a_panic_in_the_unit_becomes_an_error_and_the_instance_can_be_reset() {
    let c = instantiate("panics");
    assert_eq!(set(c, PANIC_AT.0, 0.15), FMI2_OK);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.1, 1), FMI2_OK);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.1, 0.1, 1), FMI2_OK);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.2, 0.1, 1), FMI2_ERROR);
    assert!(logged("the unit panicked: deliberate panic at t = 0.2"));
    // The instance is in the error state: stepping is refused, getters still answer.
    assert_eq!(fmi2_do_step::<Lag>(c, 0.2, 0.1, 1), FMI2_ERROR);
    assert_eq!(get(c, X.0).0, FMI2_OK);
    assert_eq!(fmi2_reset::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.1, 1), FMI2_OK);
    fmi2_free_instance::<Lag>(c);
}

#[test]
fn freed_and_foreign_pointers_are_errors_not_crashes() {
    let c = initialized("freed");
    fmi2_free_instance::<Lag>(c);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.1, 1), FMI2_ERROR);
    assert_eq!(get(c, X.0).0, FMI2_ERROR);
    fmi2_free_instance::<Lag>(c); // double free: ignored
    let garbage = 0xdead_beef_usize as *mut c_void;
    assert_eq!(fmi2_do_step::<Lag>(garbage, 0.0, 0.1, 1), FMI2_ERROR);
}

#[test]
fn fmu_state_round_trip_is_exact_and_foreign_states_are_refused() {
    let c = initialized("states");
    let step = |t: f64| assert_eq!(fmi2_do_step::<Lag>(c, t, 0.1, 0), FMI2_OK);
    step(0.0);
    let mut s: *mut c_void = std::ptr::null_mut();
    // SAFETY: valid out pointer.
    assert_eq!(unsafe { fmi2_get_fmu_state::<Lag>(c, &mut s) }, FMI2_OK);
    step(0.1);
    step(0.2);
    let (_, x_first) = get(c, X.0);
    assert_eq!(fmi2_set_fmu_state::<Lag>(c, s), FMI2_OK);
    step(0.1);
    step(0.2);
    assert_eq!(get(c, X.0).1.to_bits(), x_first.to_bits());
    // Serialize, deserialize, continue: identical again.
    let mut size = 0usize;
    // SAFETY: valid pointers and buffer sizes.
    unsafe {
        assert_eq!(fmi2_serialized_fmu_state_size::<Lag>(c, s, &mut size), FMI2_OK);
        let mut buf = vec![0 as c_char; size];
        assert_eq!(fmi2_serialize_fmu_state::<Lag>(c, s, buf.as_mut_ptr(), size), FMI2_OK);
        assert_eq!(fmi2_serialize_fmu_state::<Lag>(c, s, buf.as_mut_ptr(), size - 1), FMI2_ERROR);
        let mut s2: *mut c_void = std::ptr::null_mut();
        assert_eq!(fmi2_deserialize_fmu_state::<Lag>(c, buf.as_ptr(), size, &mut s2), FMI2_OK);
        assert_eq!(fmi2_set_fmu_state::<Lag>(c, s2), FMI2_OK);
        step(0.1);
        step(0.2);
        assert_eq!(get(c, X.0).1.to_bits(), x_first.to_bits());
        // Garbage bytes are refused.
        let junk = [7 as c_char; 5];
        let mut s3: *mut c_void = std::ptr::null_mut();
        assert_eq!(fmi2_deserialize_fmu_state::<Lag>(c, junk.as_ptr(), junk.len(), &mut s3), FMI2_ERROR);
        assert!(s3.is_null());
        // Free twice: the second is refused; freeing null is fine.
        assert_eq!(fmi2_free_fmu_state::<Lag>(c, &mut s), FMI2_OK);
        assert!(s.is_null());
        let mut stale = s2;
        assert_eq!(fmi2_free_fmu_state::<Lag>(c, &mut s2), FMI2_OK);
        assert_eq!(fmi2_free_fmu_state::<Lag>(c, &mut stale), FMI2_ERROR);
        assert_eq!(fmi2_set_fmu_state::<Lag>(c, stale), FMI2_ERROR);
        assert_eq!(fmi2_free_fmu_state::<Lag>(c, std::ptr::null_mut()), FMI2_OK);
    }
    // A state of another instance is refused.
    let other = initialized("other");
    let mut so: *mut c_void = std::ptr::null_mut();
    // SAFETY: valid out pointer.
    assert_eq!(unsafe { fmi2_get_fmu_state::<Lag>(other, &mut so) }, FMI2_OK);
    assert_eq!(fmi2_set_fmu_state::<Lag>(c, so), FMI2_ERROR);
    fmi2_free_instance::<Lag>(c);
    fmi2_free_instance::<Lag>(other);
}

#[test]
fn two_instances_are_independent_and_match_the_closed_form() {
    let a = initialized("a");
    let b = initialized("b");
    assert_eq!(set(b, U.0, 5.0), FMI2_OK);
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(fmi2_do_step::<Lag>(a, t, 0.05, 1), FMI2_OK);
        assert_eq!(fmi2_do_step::<Lag>(b, t, 0.05, 1), FMI2_OK);
        t += 0.05;
    }
    // x(t) = u (1 - e^{-t/tau}) from x(0) = 0 (closed form of the lag).
    let xa = get(a, X.0).1;
    let xb = get(b, X.0).1;
    assert!((xa - (1.0 - (-t / 0.5f64).exp())).abs() < 1e-12);
    assert!((xb - 5.0 * (1.0 - (-t / 0.5f64).exp())).abs() < 1e-12);
    // Direct feedthrough: setting the input changes y at once.
    assert_eq!(set(a, U.0, 3.0), FMI2_OK);
    assert!((get(a, Y.0).1 - (xa + 3.0)).abs() < 1e-15);
    fmi2_free_instance::<Lag>(a);
    fmi2_free_instance::<Lag>(b);
}

#[test]
fn input_derivatives_are_refused_without_the_capability() {
    let c = initialized("deriv");
    let (vr, order, v) = (U.0, 1 as c_int, 1.0);
    // SAFETY: one element each.
    assert_eq!(unsafe { fmi2_set_real_input_derivatives::<Lag>(c, &vr, 1, &order, &v) }, FMI2_ERROR);
    assert!(logged("canInterpolateInputs"));
    let (k, mut out) = (X.0, 0.0);
    // SAFETY: one element each.
    assert_eq!(unsafe { fmi2_get_directional_derivative::<Lag>(c, &k, 1, &vr, 1, &v, &mut out) }, FMI2_ERROR);
    fmi2_free_instance::<Lag>(c);
}

#[test]
fn file_uris_become_paths() {
    assert_eq!(file_uri_to_path("file:///a/b%20c/res").unwrap().to_str().unwrap(), "/a/b c/res");
    assert_eq!(file_uri_to_path("file:/x/y").unwrap().to_str().unwrap(), "/x/y");
    assert!(file_uri_to_path("http://x").is_none());
}

#[test]
fn pending_outputs_are_computed_once_when_read_with_the_new_inputs() {
    // A step that returns CompletedOutputsPending leaves the outputs to the next
    // read: after the master sets the inputs at the step end, one evaluation
    // gives outputs from the new state and the new input; a step that writes its
    // outputs (Completed) costs a second evaluation for the same values.
    let x_end = 1.0 + (0.0 - 1.0) * (-0.1f64 / 0.5).exp(); // exact lag from x = 0, u = 1
    let mut counts = Vec::new();
    for lazy in [0.0, 1.0] {
        let c = instantiate(&format!("lazy{lazy}"));
        assert_eq!(fmi2_setup_experiment::<Lag>(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(set(c, LAZY.0, lazy), FMI2_OK);
        assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_OK);
        assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_OK);
        let n0 = get(c, EVALS.0).1;
        assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.1, 1), FMI2_OK);
        assert_eq!(set(c, U.0, 3.0), FMI2_OK);
        let (s, y) = get(c, Y.0);
        assert_eq!(s, FMI2_OK);
        assert!((y - (x_end + 3.0)).abs() < 1e-15, "lazy {lazy}: y = {y}");
        assert!((get(c, X.0).1 - x_end).abs() < 1e-15);
        counts.push(get(c, EVALS.0).1 - n0);
        // Reading without a new input right after a pending step: the held input.
        assert_eq!(fmi2_do_step::<Lag>(c, 0.1, 0.1, 1), FMI2_OK);
        let x2 = 3.0 + (x_end - 3.0) * (-0.1f64 / 0.5).exp();
        assert!((get(c, Y.0).1 - (x2 + 3.0)).abs() < 1e-14);
        fmi2_free_instance::<Lag>(c);
    }
    assert_eq!(counts, vec![2.0, 1.0], "evaluations per step (Completed, CompletedOutputsPending)");
}

// ---------------------------------------------------------------------------
// FMI 3.0: the same unit through its fmi3* functions (the shims export_fmu!
// generated above, called as the C importer would).

use __fmi3_exports as f3;

static LOG3: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// The FMI 3.0 logger (not variadic).
unsafe extern "C" fn capture3(_env: *mut c_void, status: c_int, _cat: *const c_char, msg: *const c_char) {
    // SAFETY: the FMU passes a NUL-terminated message.
    let m = unsafe { CStr::from_ptr(msg) }.to_string_lossy().into_owned();
    LOG3.lock().unwrap().push(format!("[{status}] {m}"));
}

fn logged3(needle: &str) -> bool {
    LOG3.lock().unwrap().iter().any(|l| l.contains(needle))
}

fn instantiate3(name: &str, token: &str, event_mode: bool) -> *mut c_void {
    let (n, t) = (CString::new(name).unwrap(), CString::new(token).unwrap());
    // SAFETY: valid strings; no intermediate variables.
    unsafe { f3::fmi3InstantiateCoSimulation(n.as_ptr(), t.as_ptr(), c"".as_ptr(), false, false, event_mode, false, std::ptr::null(), 0, std::ptr::null_mut(), Some(capture3), None) }
}

fn initialized3(name: &str) -> *mut c_void {
    let c = instantiate3(name, &exported::<Lag>().token3, false);
    assert!(!c.is_null());
    assert_eq!(f3::fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), FMI2_OK);
    assert_eq!(f3::fmi3ExitInitializationMode(c), FMI2_OK);
    c
}

fn get3(c: *mut c_void, vr: u32) -> (c_int, f64) {
    let mut v = f64::NAN;
    // SAFETY: one element each.
    let s = unsafe { f3::fmi3GetFloat64(c, &vr, 1, &mut v, 1) };
    (s, v)
}

/// One fmi3DoStep; returns (status, terminateSimulation, lastSuccessfulTime).
fn step3(c: *mut c_void, t: f64, h: f64) -> (c_int, bool, f64) {
    let (mut ev, mut term, mut early, mut last) = (true, true, true, f64::NAN);
    // SAFETY: valid out pointers.
    let s = unsafe { f3::fmi3DoStep(c, t, h, false, &mut ev, &mut term, &mut early, &mut last) };
    if s == FMI2_OK {
        assert!(!ev && !early, "never event handling nor early return");
    }
    (s, term, last)
}

#[test]
fn fmi3_instantiation_checks_token_name_and_event_mode() {
    let token = exported::<Lag>().token3.clone();
    assert_ne!(token, exported::<Lag>().guid, "the FMI 3.0 token is not the FMI 2.0 GUID");
    assert!(instantiate3("bad-token", "{nope}", false).is_null());
    assert!(logged3("instantiationToken `{nope}` does not match"));
    // The FMI 2.0 GUID is not an FMI 3.0 token.
    assert!(instantiate3("guid", &exported::<Lag>().guid, false).is_null());
    assert!(instantiate3("", &token, false).is_null());
    assert!(logged3("instanceName is null or empty"));
    assert!(instantiate3("events", &token, true).is_null());
    assert!(logged3("this FMU has no event mode"));
    // SAFETY: a null name and token, as a misbehaving importer might pass.
    let c = unsafe { f3::fmi3InstantiateCoSimulation(std::ptr::null(), std::ptr::null(), std::ptr::null(), false, false, false, false, std::ptr::null(), 0, std::ptr::null_mut(), None, None) };
    assert!(c.is_null());
    // SAFETY: as above.
    let me = unsafe { f3::fmi3InstantiateModelExchange(c"me".as_ptr(), c"x".as_ptr(), std::ptr::null(), false, false, std::ptr::null_mut(), Some(capture3)) };
    assert!(me.is_null());
    assert!(logged3("co-simulation only"));
    // SAFETY: static string.
    assert_eq!(unsafe { CStr::from_ptr(f3::fmi3GetVersion()) }.to_str().unwrap(), "3.0");
}

#[test]
fn fmi3_steps_equal_fmi2_bit_for_bit_and_time_reads_back() {
    let c3 = initialized3("lag3");
    let c2 = initialized("lag2");
    let u = 2.5f64;
    // SAFETY: one element each.
    assert_eq!(unsafe { f3::fmi3SetFloat64(c3, &U.0, 1, &u, 1) }, FMI2_OK);
    assert_eq!(set(c2, U.0, u), FMI2_OK);
    let mut t = 0.0;
    for _ in 0..20 {
        let (s, term, last) = step3(c3, t, 0.05);
        assert_eq!((s, term), (FMI2_OK, false));
        assert_eq!(fmi2_do_step::<Lag>(c2, t, 0.05, 0), FMI2_OK);
        t += 0.05;
        assert_eq!(last, t);
        for vr in [X.0, Y.0, EVALS.0] {
            assert_eq!(get3(c3, vr).1.to_bits(), get(c2, vr).1.to_bits(), "vr {vr} at t = {t}");
        }
    }
    let time_vr = exported::<Lag>().time_vr;
    assert_eq!(get3(c3, time_vr), (FMI2_OK, t));
    assert_eq!(f3::fmi3Terminate(c3), FMI2_OK);
    f3::fmi3FreeInstance(c3);
    fmi2_free_instance::<Lag>(c2);
}

#[test]
fn fmi3_misuse_returns_error_with_a_message_and_leaves_the_instance_usable() {
    let c = initialized3("misuse3");
    let time_vr = exported::<Lag>().time_vr;
    let (mut v, one) = ([0.0f64; 2], 1.0f64);
    // SAFETY: each call passes what its comment says; the FMU must cope.
    unsafe {
        // Null arrays with elements.
        assert_eq!(f3::fmi3GetFloat64(c, std::ptr::null(), 1, v.as_mut_ptr(), 1), FMI2_ERROR);
        assert!(logged3("valueReferences is a null pointer with 1 elements"));
        assert_eq!(f3::fmi3GetFloat64(c, &X.0, 1, std::ptr::null_mut(), 1), FMI2_ERROR);
        // Array sizes that do not match (every variable is a scalar).
        assert_eq!(f3::fmi3GetFloat64(c, &X.0, 1, v.as_mut_ptr(), 2), FMI2_ERROR);
        assert!(logged3("nValues = 2 for 1 value references"));
        assert_eq!(f3::fmi3SetFloat64(c, &U.0, 1, &one, 0), FMI2_ERROR);
        // Unknown value reference; a type the variable is not.
        assert_eq!(f3::fmi3GetFloat64(c, &999, 1, v.as_mut_ptr(), 1), FMI2_ERROR);
        assert!(logged3("unknown value reference 999"));
        let mut i = 0i32;
        assert_eq!(f3::fmi3GetInt32(c, &X.0, 1, &mut i, 1), FMI2_ERROR);
        assert!(logged3("is `x`, a Float64 variable, not Int32"));
        let mut f = 0.0f32;
        assert_eq!(f3::fmi3GetFloat32(c, &X.0, 1, &mut f, 1), FMI2_ERROR);
        let mut b = false;
        assert_eq!(f3::fmi3GetBoolean(c, &time_vr, 1, &mut b, 1), FMI2_ERROR);
        assert!(logged3("is `time`, a Float64 variable, not Boolean"));
        // Setting time, an output, a non-finite value.
        assert_eq!(f3::fmi3SetFloat64(c, &time_vr, 1, &one, 1), FMI2_ERROR);
        assert!(logged3("`time` is the independent variable and cannot be set"));
        assert_eq!(f3::fmi3SetFloat64(c, &X.0, 1, &one, 1), FMI2_ERROR);
        assert_eq!(f3::fmi3SetFloat64(c, &U.0, 1, &f64::NAN, 1), FMI2_ERROR);
        // A null output pointer of fmi3DoStep: refused before stepping.
        let (mut ev, mut early, mut last) = (false, false, 0.0);
        assert_eq!(f3::fmi3DoStep(c, 0.0, 0.1, false, &mut ev, std::ptr::null_mut(), &mut early, &mut last), FMI2_ERROR);
        assert!(logged3("terminateSimulation is a null pointer"));
        // A step from the wrong time.
        assert_eq!(step3(c, 1.0, 0.1).0, FMI2_ERROR);
        // An FMI 2.0 function on an FMI 3.0 instance, and the other way round.
        assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.1, 0), FMI2_ERROR);
        assert!(logged3("fmi2DoStep: this instance was instantiated through FMI 3.0 and answers only fmi3* functions"));
        let c2 = initialized("fmi2-instance");
        assert_eq!(step3(c2, 0.0, 0.1).0, FMI2_ERROR);
        assert!(logged("fmi3DoStep: this instance was instantiated through FMI 2.0 and answers only fmi2* functions"));
        fmi2_free_instance::<Lag>(c2);
        // What the FMU does not have.
        assert_eq!(f3::fmi3EnterEventMode(c), FMI2_ERROR);
        assert_eq!(f3::fmi3EnterStepMode(c), FMI2_ERROR);
        assert_eq!(f3::fmi3EnterConfigurationMode(c), FMI2_ERROR);
        assert_eq!(f3::fmi3GetShiftDecimal(c, &X.0, 1, v.as_mut_ptr()), FMI2_ERROR);
        assert!(logged3("this FMU has no clocks"));
        let mut sens = 0.0;
        assert_eq!(f3::fmi3GetDirectionalDerivative(c, &Y.0, 1, &U.0, 1, &one, 1, &mut sens, 1), FMI2_ERROR);
        assert!(logged3("does not provide directional derivatives"));
        assert_eq!(f3::fmi3GetDirectionalDerivative(c, &Y.0, 1, &U.0, 1, &one, 2, &mut sens, 1), FMI2_ERROR);
        assert!(logged3("nSeed = 2 for 1 knowns"));
        // A C bool array holding a byte other than 0 or 1 is read as a byte: no bool is made of it.
        let byte = 2u8;
        assert_eq!(f3::fmi3SetBoolean(c, &X.0, 1, (&byte as *const u8).cast::<bool>(), 1), FMI2_ERROR);
        // A freed instance.
        let gone = initialized3("gone");
        f3::fmi3FreeInstance(gone);
        assert_eq!(step3(gone, 0.0, 0.1).0, FMI2_ERROR);
    }
    // After all that, the instance still steps and reads.
    assert_eq!(step3(c, 0.0, 0.1), (FMI2_OK, false, 0.1));
    assert_eq!(get3(c, time_vr), (FMI2_OK, 0.1));
    f3::fmi3FreeInstance(c);
}

#[test]
fn fmi3_fmu_state_and_serialization_round_trip_exactly() {
    let c = initialized3("states3");
    assert_eq!(step3(c, 0.0, 0.1).0, FMI2_OK);
    let mut s: *mut c_void = std::ptr::null_mut();
    // SAFETY: valid pointers and buffer sizes throughout.
    unsafe {
        assert_eq!(f3::fmi3GetFMUState(c, &mut s), FMI2_OK);
        assert_eq!(step3(c, 0.1, 0.1).0, FMI2_OK);
        let first = get3(c, X.0).1;
        assert_eq!(f3::fmi3SetFMUState(c, s), FMI2_OK);
        assert_eq!(get3(c, exported::<Lag>().time_vr).1, 0.1);
        assert_eq!(step3(c, 0.1, 0.1).0, FMI2_OK);
        assert_eq!(get3(c, X.0).1.to_bits(), first.to_bits());
        let mut size = 0usize;
        assert_eq!(f3::fmi3SerializedFMUStateSize(c, s, &mut size), FMI2_OK);
        let mut buf = vec![0u8; size];
        assert_eq!(f3::fmi3SerializeFMUState(c, s, buf.as_mut_ptr(), size), FMI2_OK);
        assert_eq!(f3::fmi3SerializeFMUState(c, s, buf.as_mut_ptr(), size - 1), FMI2_ERROR);
        let mut s2: *mut c_void = std::ptr::null_mut();
        assert_eq!(f3::fmi3DeserializeFMUState(c, buf.as_ptr(), size, &mut s2), FMI2_OK);
        assert_eq!(f3::fmi3SetFMUState(c, s2), FMI2_OK);
        assert_eq!(step3(c, 0.1, 0.1).0, FMI2_OK);
        assert_eq!(get3(c, X.0).1.to_bits(), first.to_bits());
        let junk = [7u8; 5];
        let mut s3: *mut c_void = std::ptr::null_mut();
        assert_eq!(f3::fmi3DeserializeFMUState(c, junk.as_ptr(), junk.len(), &mut s3), FMI2_ERROR);
        assert!(s3.is_null());
        assert_eq!(f3::fmi3FreeFMUState(c, &mut s), FMI2_OK);
        assert_eq!(f3::fmi3FreeFMUState(c, &mut s2), FMI2_OK);
        assert_eq!(f3::fmi3FreeFMUState(c, std::ptr::null_mut()), FMI2_OK);
    }
    f3::fmi3FreeInstance(c);
}

/// A Real set outside its declared `[min, max]` is refused and the bounds
/// themselves are accepted (`gain` is declared in [0, 10]; the check had no
/// test until mutation testing, `scripts/mutants abi`, found it).
#[test]
fn a_real_outside_its_declared_range_is_refused_and_its_bounds_are_accepted() {
    let c = initialized("range");
    for (v, status) in [(-0.5, FMI2_ERROR), (0.0, FMI2_OK), (10.0, FMI2_OK), (10.5, FMI2_ERROR), (3.0, FMI2_OK)] {
        assert_eq!(set(c, GAIN.0, v), status, "gain = {v}");
    }
    assert!(logged("outside [0, 10]"), "the refusal names the range");
    assert_eq!(get(c, GAIN.0), (FMI2_OK, 3.0));
    fmi2_free_instance::<Lag>(c);
}

/// An output that overflows to infinity in a step fails the step
/// (`fmi2Error`), never reaches the master as a number (a mutation-testing
/// survivor: the finiteness check replaced by `Ok(())` went unnoticed).
#[test]
fn a_step_whose_output_overflows_is_an_error() {
    let c = initialized("overflow");
    // y = gain (x + u) = 10 (x + 1e308) > f64::MAX (1.8e308): infinite.
    assert_eq!(set(c, U.0, 1e308), FMI2_OK);
    assert_eq!(set(c, GAIN.0, 10.0), FMI2_OK);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.1, 1), FMI2_ERROR);
    fmi2_free_instance::<Lag>(c);
}

/// FMI 2.0 (section 2.1.3): `fmi2Warning` means the logger was called with
/// the reason and the computation can go on. A unit's warning in a step makes
/// `fmi2DoStep` return it, logged with status fmi2Warning, and the instance
/// keeps stepping. Informative messages (status fmi2OK) reach the logger only
/// with debug logging on (`loggingOn`, `fmi2SetDebugLogging`). A parameter set
/// in initialization mode rebuilds the unit with it (the lag's closed form
/// with the new `tau`). Mutation-testing survivors: the warning status, the
/// logging switch and the rebuild after a set parameter went unnoticed.
#[test]
fn a_units_warning_makes_the_step_a_warning_and_info_needs_debug_logging() {
    let c = instantiate("warns"); // loggingOn = false
    assert_eq!(set(c, TAU.0, 0.375), FMI2_OK);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_OK);
    assert!(!logged("built with tau = 0.375"), "an info message with debug logging off");
    // SAFETY: no categories.
    assert_eq!(unsafe { fmi2_set_debug_logging::<Lag>(c, 1, 0, std::ptr::null()) }, FMI2_OK);
    assert_eq!(set(c, TAU.0, 0.625), FMI2_OK);
    assert_eq!(set(c, WARN_ABOVE.0, 0.125), FMI2_OK);
    assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_OK);
    assert!(logged("[0] built with tau = 0.625"), "the rebuild's info message, status fmi2OK");
    // x(t) = 1 - e^{-t/tau} from x = 0, u = 1: 0.0769 at t = 0.05 (below
    // 0.125), 0.1479 at t = 0.1 and 0.2134 at t = 0.15 (above).
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.05, 1), FMI2_OK);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.05, 0.05, 1), FMI2_WARNING);
    let warned = |l: &String| l.starts_with(&format!("[{FMI2_WARNING}] x = ")) && l.ends_with("ends above warn_above = 0.125");
    assert!(LOG.lock().unwrap().iter().any(warned), "the warning, logged with status fmi2Warning");
    assert_eq!(fmi2_do_step::<Lag>(c, 0.1, 0.05, 1), FMI2_WARNING, "a warning leaves the instance stepping");
    let x = get(c, X.0).1;
    assert!((x - (1.0 - (-0.15f64 / 0.625).exp())).abs() < 1e-15, "x = {x}: the lag with tau = 0.625");
    fmi2_free_instance::<Lag>(c);
}

/// FMI 2.0 (section 2.1.8): `fmi2GetFMUstate` with `*FMUstate` already a
/// state of this instance overwrites that state (the pointer stays), and its
/// serialization is then of the new content. Mutation-testing survivors: the
/// overwrite (`Snapshot::clone_from`) replaced by nothing, and the stale
/// serialization kept, went unnoticed.
#[test]
fn getting_the_state_into_an_existing_one_overwrites_it() {
    let c = initialized("overwrite");
    let step = |t: f64| fmi2_do_step::<Lag>(c, t, 0.1, 0);
    let last_time = || {
        let mut t = f64::NAN;
        // SAFETY: one element.
        assert_eq!(unsafe { fmi2_get_real_status::<Lag>(c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) }, FMI2_OK);
        t
    };
    let serialized = |s: *mut c_void| {
        let mut size = 0usize;
        // SAFETY: valid pointers, a buffer of the size asked for.
        unsafe {
            assert_eq!(fmi2_serialized_fmu_state_size::<Lag>(c, s, &mut size), FMI2_OK);
            let mut buf = vec![0 as c_char; size];
            assert_eq!(fmi2_serialize_fmu_state::<Lag>(c, s, buf.as_mut_ptr(), size), FMI2_OK);
            buf
        }
    };
    assert_eq!(step(0.0), FMI2_OK);
    let mut s: *mut c_void = std::ptr::null_mut();
    // SAFETY: valid out pointer.
    assert_eq!(unsafe { fmi2_get_fmu_state::<Lag>(c, &mut s) }, FMI2_OK);
    let at_01 = serialized(s);
    assert_eq!(step(0.1), FMI2_OK);
    let (first, x_02) = (s, get(c, X.0).1);
    // SAFETY: `s` is a state of this instance.
    assert_eq!(unsafe { fmi2_get_fmu_state::<Lag>(c, &mut s) }, FMI2_OK);
    assert_eq!(s, first, "the existing state is overwritten, not a new one made");
    assert_eq!(step(0.2), FMI2_OK);
    assert_eq!(fmi2_set_fmu_state::<Lag>(c, s), FMI2_OK);
    assert_eq!(last_time(), 0.2, "the state holds t = 0.1 + 0.1, not the first t = 0.1");
    assert_eq!(get(c, X.0).1.to_bits(), x_02.to_bits());
    assert_eq!(step(0.1), FMI2_ERROR, "a step from the overwritten time");
    // The serialization follows the overwrite: it restores t = 0.2 too.
    let at_02 = serialized(s);
    assert_ne!(at_02, at_01);
    let mut s2: *mut c_void = std::ptr::null_mut();
    // SAFETY: the bytes just serialized; a null slot asks for a new state.
    assert_eq!(unsafe { fmi2_deserialize_fmu_state::<Lag>(c, at_02.as_ptr(), at_02.len(), &mut s2) }, FMI2_OK);
    assert_eq!(step(0.2), FMI2_OK);
    assert_eq!(fmi2_set_fmu_state::<Lag>(c, s2), FMI2_OK);
    assert_eq!(last_time(), 0.2);
    fmi2_free_instance::<Lag>(c);
}

/// FMI 2.0 (section 4.2.4): a tunable parameter may be set between steps; the
/// unit goes on from its state with the new value (only initialization mode
/// rebuilds the unit from its parameters). After 5 steps of 0.1 the lag is at
/// x = 1 - e^{-0.5/0.5} = 1 - 1/e (closed form) whatever the gain; setting
/// `gain` to 2 then makes y = 2 (x + u) at once, through one call of the
/// unit's `tunable_changed` (none while nothing changed). Mutation-testing
/// survivors: a rebuild in step mode (the state back to x = 0), and
/// `tunable_changed` skipped or called on every read, went unnoticed.
#[test]
fn a_tunable_parameter_set_between_steps_keeps_the_state() {
    let c = initialized("tunable");
    let mut t = 0.0;
    for _ in 0..5 {
        assert_eq!(fmi2_do_step::<Lag>(c, t, 0.1, 1), FMI2_OK);
        t += 0.1;
    }
    let x_end = 1.0 - (-1.0f64).exp();
    assert_eq!(set(c, GAIN.0, 2.0), FMI2_OK);
    let (x, y) = (get(c, X.0).1, get(c, Y.0).1);
    // Exact exponential steps agree with the closed form to rounding: measured
    // 0 for x and y at t = 0.5, 1.1e-16 at t = 0.6; the bounds are two ulps
    // (x near 0.63 and 0.70: 1.1e-16 each; y near 3.3: 4.4e-16) and 3x.
    assert!((x - x_end).abs() < 2.3e-16, "x = {x}, closed form {x_end}");
    assert!((y - 2.0 * (x_end + 1.0)).abs() < 9e-16, "y = {y}");
    assert_eq!(fmi2_do_step::<Lag>(c, t, 0.1, 1), FMI2_OK);
    let x6 = 1.0 - (-1.2f64).exp();
    assert!((get(c, X.0).1 - x6).abs() < 3.4e-16);
    assert_eq!(get(c, TUNINGS.0).1, 1.0, "tunable_changed once, for the one change");
    fmi2_free_instance::<Lag>(c);
}

/// FMI 2.0 (section 4.2.1, `fmi2SetupExperiment`): the start time is the
/// first communication point, and with `stopTimeDefined` a step beyond the
/// stop time is an error; a stop time before the start time and a
/// non-finite start time are refused; a defined tolerance reaches the unit. The lag from t0 = 2 by 0.25 reaches
/// x = 1 - e^{-0.5/0.5} (closed form, tau = 0.5; the time shift does not matter). A
/// mutation-testing survivor: `setup_experiment` replaced by `Ok(())` went
/// unnoticed.
#[test]
fn the_experiment_sets_the_start_and_stop_time() {
    let c = instantiate("experiment");
    // SAFETY: no categories.
    assert_eq!(unsafe { fmi2_set_debug_logging::<Lag>(c, 1, 0, std::ptr::null()) }, FMI2_OK);
    assert_eq!(fmi2_setup_experiment::<Lag>(c, 0, 0.0, 2.0, 1, 1.0), FMI2_ERROR);
    assert!(logged("stopTime 1 is before startTime 2"));
    assert_eq!(fmi2_setup_experiment::<Lag>(c, 0, 0.0, f64::INFINITY, 0, 0.0), FMI2_ERROR);
    assert!(logged("startTime inf is not finite"));
    assert_eq!(fmi2_setup_experiment::<Lag>(c, 1, 3.5e-7, 2.0, 1, 2.5), FMI2_OK);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_OK);
    assert!(logged("built with tau = 0.5, tolerance Some(3.5e-7)"), "the unit sees the defined tolerance");
    assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.25, 1), FMI2_ERROR, "the first point is the start time, not 0");
    assert_eq!(fmi2_do_step::<Lag>(c, 2.0, 0.25, 1), FMI2_OK);
    assert_eq!(fmi2_do_step::<Lag>(c, 2.25, 0.5, 1), FMI2_ERROR, "2.75 is beyond the stop time 2.5");
    assert!(logged("goes beyond the stop time 2.5"));
    assert_eq!(fmi2_do_step::<Lag>(c, 2.25, 0.25, 1), FMI2_OK, "up to the stop time itself");
    let x = get(c, X.0).1;
    // Measured 0 against the closed form; the bound is two ulps near 0.63.
    assert!((x - (1.0 - (-1.0f64).exp())).abs() < 2.3e-16, "x = {x}");
    fmi2_free_instance::<Lag>(c);
}

/// The communication point must be the FMU's time and a step must not pass
/// the stop time (FMI 2.0, section 4.2.2), up to a rounding tolerance of
/// 1e-9 relative (at least 1e-9 absolute) for a master's accumulated sums:
/// the tolerance itself is accepted, twice it is refused, and it scales with
/// the time (at t = 1000 it is 1e-6). Mutation-testing survivors: the
/// tolerances' arithmetic and their inclusive boundaries went unnoticed.
#[test]
fn communication_points_and_the_stop_time_are_matched_within_rounding() {
    let c = instantiate("rounding");
    assert_eq!(fmi2_setup_experiment::<Lag>(c, 0, 0.0, 0.0, 1, 1.0), FMI2_OK);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_OK);
    // From the time 0: 2e-9 off is refused, 1e-9 off (the tolerance, exactly) accepted.
    assert_eq!(fmi2_do_step::<Lag>(c, 2e-9, 0.5, 1), FMI2_ERROR);
    assert_eq!(fmi2_do_step::<Lag>(c, 1e-9, 0.5, 1), FMI2_OK);
    // The step ends at 1e-9 + 0.5; the stop time 1 with its tolerance 1e-9:
    // a step to 1 + 2e-9 is refused, one to exactly 1 + 1e-9 accepted.
    let t = 1e-9 + 0.5;
    let end = 1.0 + 1e-9;
    assert_eq!(fmi2_do_step::<Lag>(c, t, (1.0 + 2e-9) - t, 1), FMI2_ERROR);
    assert!(logged("goes beyond the stop time 1"));
    let h = end - t;
    assert_eq!(t + h, end, "the step ends on the bound exactly");
    assert_eq!(fmi2_do_step::<Lag>(c, t, h, 1), FMI2_OK);
    fmi2_free_instance::<Lag>(c);
    // At t = 1000 the tolerance is 1e-6: 5e-7 off is accepted, 2e-6 refused;
    // past the stop time 1001 (tolerance 1.001e-6) likewise.
    let c = instantiate("rounding-1000");
    assert_eq!(fmi2_setup_experiment::<Lag>(c, 0, 0.0, 1000.0, 1, 1001.0), FMI2_OK);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_do_step::<Lag>(c, 1000.0 + 2e-6, 0.5, 1), FMI2_ERROR);
    assert_eq!(fmi2_do_step::<Lag>(c, 1000.0 + 5e-7, 0.5, 1), FMI2_OK);
    let t = 1000.0 + 5e-7 + 0.5;
    assert_eq!(fmi2_do_step::<Lag>(c, t, 1001.0 + 2e-6 - t, 1), FMI2_ERROR);
    assert_eq!(fmi2_do_step::<Lag>(c, t, 1001.0 + 5e-7 - t, 1), FMI2_OK);
    fmi2_free_instance::<Lag>(c);
}

/// A discarded step and a unit's request to terminate, as FMI 2.0 (section
/// 4.2.2) reports them: both `fmi2Discard`; `fmi2GetBooleanStatus
/// (fmi2Terminated)` tells them apart, and `fmi2LastSuccessfulTime` is the
/// step's start for a discard (a shorter retry from there is accepted) and
/// its end for a termination (after which no step is accepted). FMI 3.0
/// (section 4.2.2): a discard is `fmi3Discard` with `lastSuccessfulTime` the
/// start; the request to terminate is `fmi3OK` with `terminateSimulation`.
/// The steps have no asynchronous part: `fmi2CancelStep` and
/// `fmi2GetStatus` are errors, and so are the Integer and String statuses.
/// Mutation-testing survivors: the time of a terminating step,
/// `fmi2CancelStep` and the Integer and String statuses went unnoticed.
#[test]
fn a_discarded_step_stays_and_a_terminating_step_ends_the_run() {
    let c = instantiate("discards");
    assert_eq!(set(c, DISCARD_H.0, 0.2), FMI2_OK);
    assert_eq!(set(c, END_AT.0, 0.5), FMI2_OK);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_OK);
    let status = || {
        let (mut last, mut term) = (f64::NAN, -1);
        // SAFETY: one element each.
        unsafe {
            assert_eq!(fmi2_get_real_status::<Lag>(c, FMI2_LAST_SUCCESSFUL_TIME, &mut last), FMI2_OK);
            assert_eq!(fmi2_get_boolean_status::<Lag>(c, FMI2_TERMINATED, &mut term), FMI2_OK);
        }
        (last, term)
    };
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.25, 1), FMI2_DISCARD);
    assert!(logged("fmi2DoStep from t = 0 with h = 0.25 discarded: h = 0.25 is longer than discard_h"));
    assert_eq!(status(), (0.0, 0));
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.25, 1), FMI2_DISCARD);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.0, 0.125, 1), FMI2_OK);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.125, 0.125, 1), FMI2_OK);
    assert_eq!(status(), (0.25, 0));
    assert_eq!(fmi2_do_step::<Lag>(c, 0.25, 0.125, 1), FMI2_OK);
    // 0.375 + 0.125 = 0.5 = end_at: the unit asks to terminate at the step's end.
    assert_eq!(fmi2_do_step::<Lag>(c, 0.375, 0.125, 1), FMI2_DISCARD);
    assert!(logged("the unit asks to terminate at t = 0.5: end_at = 0.5 reached"));
    assert_eq!(status(), (0.5, 1));
    // x(0.5) = 1 - e^{-0.5/0.5} (closed form; measured 0 apart, bound two ulps near 0.63).
    assert!((get(c, X.0).1 - (1.0 - (-1.0f64).exp())).abs() < 2.3e-16);
    assert_eq!(fmi2_do_step::<Lag>(c, 0.5, 0.125, 1), FMI2_ERROR);
    assert!(logged("the unit asked to terminate; no further steps"));
    assert_eq!(fmi2_cancel_step::<Lag>(c), FMI2_ERROR);
    assert!(logged("there is no pending step to cancel"));
    let mut s = FMI2_OK;
    // SAFETY: one element.
    assert_eq!(unsafe { fmi2_get_status::<Lag>(c, FMI2_DO_STEP_STATUS, &mut s) }, FMI2_ERROR);
    // FMI 2.0 defines no Integer status, and the String one (fmi2PendingStatus) only for a pending step.
    assert_eq!(fmi2_get_integer_status::<Lag>(c, FMI2_DO_STEP_STATUS), FMI2_ERROR);
    assert_eq!(fmi2_get_string_status::<Lag>(c, FMI2_PENDING_STATUS), FMI2_ERROR);
    assert!(logged("has no String value"));
    fmi2_free_instance::<Lag>(c);

    let c = instantiate3("discards3", &exported::<Lag>().token3, false);
    // SAFETY: one element each.
    unsafe {
        assert_eq!(f3::fmi3SetFloat64(c, &DISCARD_H.0, 1, &0.2, 1), FMI2_OK);
        assert_eq!(f3::fmi3SetFloat64(c, &END_AT.0, 1, &0.5, 1), FMI2_OK);
    }
    assert_eq!(f3::fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), FMI2_OK);
    assert_eq!(f3::fmi3ExitInitializationMode(c), FMI2_OK);
    assert_eq!(step3(c, 0.0, 0.25), (sys3::FMI3_DISCARD, false, 0.0));
    assert_eq!(step3(c, 0.0, 0.125), (FMI2_OK, false, 0.125));
    assert_eq!(step3(c, 0.125, 0.375), (sys3::FMI3_DISCARD, false, 0.125));
    assert_eq!(step3(c, 0.125, 0.125), (FMI2_OK, false, 0.25));
    assert_eq!(step3(c, 0.25, 0.125), (FMI2_OK, false, 0.375));
    assert_eq!(step3(c, 0.375, 0.125), (FMI2_OK, true, 0.5));
    assert_eq!(step3(c, 0.5, 0.125).0, FMI2_ERROR);
    f3::fmi3FreeInstance(c);
}

/// FMI 3.0 (section 4.2, the co-simulation state machine): `fmi3Terminate`
/// is not allowed in the instantiated state, and `fmi3Reset` returns to it
/// with the start values, so a new initialization and a first step from
/// x = 0 give the closed form again, x(0.1) = 1 - e^{-0.1/0.5}.
/// Mutation-testing survivors: both functions replaced by `fmi3OK` went unnoticed.
#[test]
fn fmi3_terminate_needs_step_mode_and_reset_starts_over() {
    let c = instantiate3("reset3", &exported::<Lag>().token3, false);
    assert_eq!(f3::fmi3Terminate(c), FMI2_ERROR);
    assert!(logged3("fmi3Terminate is not allowed in state `instantiated`"));
    assert_eq!(f3::fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), FMI2_OK);
    assert_eq!(f3::fmi3ExitInitializationMode(c), FMI2_OK);
    assert_eq!(step3(c, 0.0, 0.1).0, FMI2_OK);
    assert_eq!(step3(c, 0.1, 0.1).0, FMI2_OK);
    assert_eq!(f3::fmi3Terminate(c), FMI2_OK);
    assert_eq!(f3::fmi3Reset(c), FMI2_OK);
    assert_eq!(f3::fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), FMI2_OK, "reset: instantiated again");
    assert_eq!(f3::fmi3ExitInitializationMode(c), FMI2_OK);
    assert_eq!(step3(c, 0.0, 0.1), (FMI2_OK, false, 0.1));
    // Measured 0 apart from the closed form; the bound is two ulps near 0.18.
    assert!((get3(c, X.0).1 - (1.0 - (-0.2f64).exp())).abs() < 5.6e-17);
    f3::fmi3FreeInstance(c);
}

/// A getter refused for its arguments leaves the instance as it was (module
/// doc of `abi`): with inputs just set, a call with a null value array computes
/// no outputs. Counted by the unit's own `evaluations` output: each read of
/// stale outputs is exactly one `compute_outputs` (n0 counts the first read);
/// an input set after the refused call makes the outputs stale again, so the
/// next read is one evaluation after n0, two had the refused call computed.
/// The same body serves FMI 2.0 and 3.0, so both are checked.
#[test]
fn a_getter_refused_for_a_null_value_array_computes_no_outputs() {
    let vr = Y.0;
    // FMI 2.0.
    let c = initialized("null-value2");
    let n0 = get(c, EVALS.0).1;
    assert_eq!(set(c, U.0, 2.0), FMI2_OK);
    // SAFETY: deliberately null output pointer, checked by the ABI.
    assert_eq!(unsafe { fmi2_get_real::<Lag>(c, &vr, 1, std::ptr::null_mut()) }, FMI2_ERROR);
    assert!(logged("value is a null pointer with 1 elements"));
    assert_eq!(set(c, U.0, 3.0), FMI2_OK);
    assert_eq!(get(c, EVALS.0).1 - n0, 1.0, "one evaluation for the read after the input was set");
    fmi2_free_instance::<Lag>(c);
    // FMI 3.0.
    let c = initialized3("null-value3");
    let n0 = get3(c, EVALS.0).1;
    let u = 2.0f64;
    // SAFETY: one element each; then a deliberately null value array.
    unsafe {
        assert_eq!(f3::fmi3SetFloat64(c, &U.0, 1, &u, 1), FMI2_OK);
        assert_eq!(f3::fmi3GetFloat64(c, &vr, 1, std::ptr::null_mut(), 1), FMI2_ERROR);
        assert_eq!(f3::fmi3SetFloat64(c, &U.0, 1, &(u + 1.0), 1), FMI2_OK);
    }
    assert!(logged3("values is a null pointer with 1 elements"));
    assert_eq!(get3(c, EVALS.0).1 - n0, 1.0, "one evaluation for the read after the input was set");
    f3::fmi3FreeInstance(c);
}

/// A unit with Int32 and Boolean variables (FMI 3.0 types), called through
/// the generic FMI 3.0 getters and setters (one `export_fmu!` per binary).
mod typed {
    use super::*;
    use fmu_export::abi::fmi3::{self, Type3};
    use fmu_export::{boolean, integer};

    declare_variables! {
        fn variables;
        N = integer("n").input().start_int(3);
        ON = boolean("on").input().start_bool(false);
        TWICE_N = integer("twice_n").output();
        NOT_ON = boolean("not_on").output();
    }

    #[derive(Clone, Serialize, Deserialize)]
    pub struct Typed;

    impl Unit for Typed {
        fn spec() -> ModelSpec {
            ModelSpec::new("typed", "typed", "Int32 and Boolean variables", variables())
        }
        fn new(_: &Store, _: &mut Ctx) -> Result<Self, UnitError> {
            Ok(Typed)
        }
        fn compute_outputs(&mut self, _: f64, s: &mut Store, _: &mut Ctx) -> Result<(), UnitError> {
            s.set_integer(TWICE_N, 2 * s.integer(N));
            s.set_boolean(NOT_ON, !s.boolean(ON));
            Ok(())
        }
        fn do_step(&mut self, t: f64, h: f64, s: &mut Store, ctx: &mut Ctx) -> Result<StepOutcome, UnitError> {
            self.compute_outputs(t + h, s, ctx)?;
            Ok(StepOutcome::Completed)
        }
    }

    fn get_int(c: *mut c_void, vr: u32) -> i32 {
        let mut v = i32::MIN;
        // SAFETY: one element each.
        assert_eq!(unsafe { fmi3::fmi3_get::<Typed, i32>(c, "fmi3GetInt32", Type3::Int32, &vr, 1, &mut v, 1, fmi3::read_int32) }, FMI2_OK);
        v
    }

    fn get_bool(c: *mut c_void, vr: u32) -> bool {
        let mut v = 7u8;
        // SAFETY: one element each; a C bool read back as its byte.
        let s = unsafe { fmi3::fmi3_get::<Typed, bool>(c, "fmi3GetBoolean", Type3::Boolean, &vr, 1, (&mut v as *mut u8).cast::<bool>(), 1, fmi3::read_boolean) };
        assert_eq!(s, FMI2_OK);
        assert!(v <= 1, "a C bool is 0 or 1, got {v}");
        v == 1
    }

    /// FMI 3.0 (section 2.2.6): `fmi3GetInt32` and `fmi3GetBoolean` read the
    /// values the unit computed from the inputs `fmi3SetInt32` and
    /// `fmi3SetBoolean` set (any non-zero byte is C `true`): twice_n = 2 n,
    /// not_on = !on, exact integers and booleans. Mutation-testing survivors:
    /// the Int32 and Boolean readers and the Boolean byte conversion went unnoticed.
    #[test]
    fn fmi3_int32_and_boolean_values_reach_the_unit_and_come_back() {
        let token = CString::new(exported::<Typed>().token3.clone()).unwrap();
        // SAFETY: valid strings; no callbacks.
        let c = unsafe {
            fmi3::fmi3_instantiate_co_simulation::<Typed>(c"typed".as_ptr(), token.as_ptr(), std::ptr::null(), false, false, false, false, std::ptr::null_mut(), None, None)
        };
        assert!(!c.is_null());
        assert_eq!(fmi3::fmi3_enter_initialization_mode::<Typed>(c, false, 0.0, 0.0, false, 0.0), FMI2_OK);
        assert_eq!(fmi3::fmi3_exit_initialization_mode::<Typed>(c), FMI2_OK);
        assert_eq!((get_int(c, TWICE_N.0), get_bool(c, NOT_ON.0)), (6, true), "from the start values n = 3, on = false");
        for (n, byte, not_on) in [(-21, 1u8, false), (7, 0, true), (0, 2, false)] {
            // SAFETY: one element each.
            unsafe {
                assert_eq!(fmi3::fmi3_set::<Typed, i32>(c, "fmi3SetInt32", Type3::Int32, &N.0, 1, &n, 1, fmi3::value_int32), FMI2_OK);
                assert_eq!(fmi3::fmi3_set::<Typed, u8>(c, "fmi3SetBoolean", Type3::Boolean, &ON.0, 1, &byte, 1, fmi3::value_boolean), FMI2_OK);
            }
            assert_eq!((get_int(c, TWICE_N.0), get_bool(c, NOT_ON.0)), (2 * n, not_on), "n = {n}, on byte {byte}");
        }
        fmi2_free_instance::<Typed>(c);
    }
}

/// The getters and setters reuse one buffer per instance for the checked value
/// references (no allocation per call). Every call must start from an empty
/// buffer: a long read, a short one, a read refused half way (an unknown value
/// reference after a good one) and a set refused half way must each see only
/// their own references. Expected values from the closed form of the lag at
/// t = 0 (x = 0, y = gain (x + u) = u, evaluations counted by the unit).
/// Caught: the getter's buffer left uncleared (the short read then returned the
/// long read's first value, 0.5). The refused set guards the setter's promise
/// (nothing written unless every element is accepted) with its buffer.
#[test]
fn reused_buffers_hold_only_the_current_calls_references() {
    let c = initialized("buffers");
    let read = |vrs: &[u32]| {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of vrs.len() elements.
        let s = unsafe { fmi2_get_real::<Lag>(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    };
    assert_eq!(set(c, U.0, 2.0), FMI2_OK);
    let (s, long) = read(&[TAU.0, U.0, X.0, Y.0, GAIN.0]);
    assert_eq!(s, FMI2_OK);
    assert_eq!(long, vec![0.5, 2.0, 0.0, 2.0, 1.0]);
    let (s, short) = read(&[Y.0]);
    assert_eq!((s, short), (FMI2_OK, vec![2.0]));
    // refused half way: an unknown reference after a good one; the next read is whole
    let (s, _) = read(&[U.0, 999]);
    assert_eq!(s, FMI2_ERROR);
    assert_eq!(read(&[GAIN.0, U.0]), (FMI2_OK, vec![1.0, 2.0]));
    // a set refused at its second element writes nothing, and the next set only its own
    let (vrs, vals) = ([U.0, X.0], [5.0, 1.0]);
    // SAFETY: arrays of 2 elements.
    assert_eq!(unsafe { fmi2_set_real::<Lag>(c, vrs.as_ptr(), 2, vals.as_ptr()) }, FMI2_ERROR);
    assert_eq!(read(&[U.0]), (FMI2_OK, vec![2.0]), "the refused set wrote nothing");
    assert_eq!(set(c, GAIN.0, 3.0), FMI2_OK);
    assert_eq!(read(&[U.0, GAIN.0, Y.0]), (FMI2_OK, vec![2.0, 3.0, 6.0]));
    fmi2_free_instance::<Lag>(c);
}

/// The instance the re-entrant logger below reads from, and what its read returned.
static REENTRANT_TARGET: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
static REENTRANT_READS: Mutex<Vec<(c_int, f64)>> = Mutex::new(Vec::new());

/// A logger that calls back into the FMU: it reads `y` of [`REENTRANT_TARGET`].
unsafe extern "C" fn reentrant(_env: *mut c_void, _name: *const c_char, _status: c_int, _cat: *const c_char, _msg: *const c_char) {
    let c = REENTRANT_TARGET.load(std::sync::atomic::Ordering::SeqCst) as *mut c_void;
    REENTRANT_READS.lock().unwrap().push(get(c, Y.0));
}

/// The messages of a call reach the logger after the instance and the registry
/// are unlocked, so a logger may call this FMU back, on the very instance that
/// logged. Here a refused set (an output) logs an error whose logger reads `y`
/// of the same instance: that read must succeed with y = gain (x + u) = 1 at
/// t = 0 (closed form). Caught: the messages passed on inside the call (the
/// read then found the instance locked: fmi2Error, "being called from
/// another thread").
#[test]
fn a_logger_may_call_the_fmu_back_from_inside_a_message() {
    // SAFETY (test only): as in `callbacks`, a non-variadic logger through the variadic type.
    let logger: fmi2CallbackLogger = unsafe { std::mem::transmute(reentrant as unsafe extern "C" fn(_, _, _, _, _)) };
    let cb = Box::leak(Box::new(fmi2CallbackFunctions { logger: Some(logger), allocate_memory: None, free_memory: None, step_finished: None, component_environment: std::ptr::null_mut() }));
    let n = CString::new("reentrant").unwrap();
    // SAFETY: valid strings and callbacks.
    let c = unsafe { fmi2_instantiate::<Lag>(n.as_ptr(), FMI2_COSIMULATION, guid().as_ptr(), std::ptr::null(), cb, 0, 0) };
    assert!(!c.is_null());
    assert_eq!(fmi2_setup_experiment::<Lag>(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
    assert_eq!(fmi2_enter_initialization_mode::<Lag>(c), FMI2_OK);
    assert_eq!(fmi2_exit_initialization_mode::<Lag>(c), FMI2_OK);
    REENTRANT_TARGET.store(c as usize, std::sync::atomic::Ordering::SeqCst);
    assert_eq!(set(c, X.0, 5.0), FMI2_ERROR, "an output cannot be set");
    assert_eq!(*REENTRANT_READS.lock().unwrap(), vec![(FMI2_OK, 1.0)]);
    fmi2_free_instance::<Lag>(c);
}
