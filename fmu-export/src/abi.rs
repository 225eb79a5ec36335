//! The FMI 2.0 and FMI 3.0 co-simulation C ABIs, generic over a [`Unit`].
//!
//! [`crate::export_fmu!`] generates one `#[no_mangle] extern "C"` shim per
//! FMI function, each a single call into the matching `fmi2_*` function here
//! or `fmi3_*` function of [`fmi3`]. Both sets live in every FMU library (the
//! standard's function names differ by their `fmi2`/`fmi3` prefix, so they
//! coexist), and the FMI 2.0 and the FMI 3.0 archive of a unit hold the same
//! binary. An instance answers
//! only the functions of the version that instantiated it. The two versions
//! share the state machine, the unit's state and its FMU states (they agree
//! on the semantics of instantiation, initialization, stepping, getting and
//! setting, FMU state and serialization); what differs is the C signatures,
//! the logger callback, the independent variable `time` FMI 3.0 declares,
//! and how `fmi3DoStep` reports termination.
//!
//! The typed getter and setter bodies are written once for both versions in
//! [`values`]; the lifecycle, step, derivative and FMU-state bodies once here,
//! each `fmi2_*` / `fmi3_*` function passing its version ([`Api`]) and its C
//! function's name.
//!
//! This module owns the FMI state machine and every check made on a call:
//!
//! - component and FMU-state pointers are opaque ids looked up in registries,
//!   never dereferenced, so a freed, foreign or garbage pointer is an
//!   `fmi2Error`, not undefined behaviour;
//! - null array pointers, unknown value references, wrong base types, setting
//!   outputs or fixed parameters, non-finite values and calls in the wrong
//!   state return `fmi2Error` with a message through the logger;
//! - panics in unit code are caught; the instance goes to the error state and
//!   the call returns `fmi2Error` with the panic message logged;
//! - instances are independent: each has its own lock, store and unit;
//! - no master code runs while an instance or the registry is locked: the
//!   messages of a call reach the logger after the call (a logger may call
//!   the FMU back, even on the instance that logged).
//!
//! Cost per call (issue #33): a call takes the registry's read lock and the
//! instance's lock (four atomic operations), allocates nothing (string
//! getters and setters aside), and checks value references against a dense
//! table (`VarCheck`) rather than the declarations; an FMU state save or
//! restore copies into the buffers of the state it overwrites (`clone_from`).
//! The checks on each element are inlined comparisons, their messages
//! written by cold functions; the getters, setters and input-derivative calls
//! check the caller's arrays in a first pass and read or write in a second,
//! with no buffer between; a directional derivative hands the unit the
//! caller's checked arrays of value references as they are; a step clears
//! the input derivatives of the Real inputs only.
//!
//! Measured (callgrind, instructions per call, unit code included, the
//! shipped inline-4's whole run, before and after these changes): the
//! combustion unit's `fmi2SetReal` 554 -> 360, `fmi2GetReal` 1115 -> 882,
//! `fmi2SetRealInputDerivatives` 400 -> 263, `fmi2GetFMUstate` 790 -> 543;
//! the crank train's `fmi2SetReal` (15 values) 3123 -> 2024, `fmi2GetReal`
//! (113 values) 20599 -> 15793; a skirt's `fmi2GetDirectionalDerivative`
//! 1802 -> 1370. `Execution::step` over the run: 3.96 G -> 3.60 G instructions.
//!
//! Argument errors (bad pointer, unknown reference, wrong state) leave the
//! instance as it was; a failure of the unit's own computation in `fmi2DoStep`
//! puts it in the error state, from which `fmi2SetFMUstate`, `fmi2Reset`, the
//! getters and `fmi2FreeInstance` are allowed.
//!
//! Architecture invariant: `unsafe` in this crate lives here only, each block
//! with a `// SAFETY:` comment; unit code never sees a raw pointer.

use crate::spec::{Causality, ModelSpec, VarType, Variability, Vr};
use crate::unit::{Ctx, LogLevel, StepOutcome, Store, Unit, UnitError};
use serde::{Deserialize, Serialize};
use std::any::{Any, TypeId};
use std::collections::HashMap;
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock, RwLock, TryLockError};

/// The FMI 2.0 C types, declared once in `fmi-sys` (the master binds the same ones).
pub use fmi_sys::fmi2 as sys;
/// The FMI 3.0 C types, declared once in `fmi-sys`.
pub use fmi_sys::fmi3 as sys3;
pub use fmi_sys::fmi2::{
    fmi2CallbackFunctions, fmi2CallbackLogger, fmi2Status, FMI2_COSIMULATION, FMI2_DISCARD, FMI2_DO_STEP_STATUS, FMI2_ERROR,
    FMI2_FATAL, FMI2_LAST_SUCCESSFUL_TIME, FMI2_OK, FMI2_PENDING_STATUS, FMI2_TERMINATED, FMI2_WARNING, TYPES_PLATFORM,
    VERSION as FMI_VERSION,
};

/// What the export layer derives once per unit type: the spec, GUID and XML.
pub struct Exported {
    /// The unit's declaration ([`Unit::spec`]), with value references assigned.
    pub spec: ModelSpec,
    /// The GUID: a hash of the model description, so that an FMU and a description of another build do not match.
    pub guid: String,
    /// [`Exported::guid`] as a C string, compared with the `fmuGUID` argument of `fmi2Instantiate`.
    pub guid_c: CString,
    /// The complete `modelDescription.xml`, returned by the `fmu_export_model_description` symbol the packer reads.
    pub xml: CString,
    /// The FMI 3.0 `instantiationToken`, compared with that of `fmi3InstantiateCoSimulation`.
    pub token3: String,
    /// The FMI 3.0 `modelDescription.xml`, returned by the `fmuExportModelDescription3` symbol.
    pub xml3: CString,
    /// The value reference of the FMI 3.0 independent variable `time`.
    pub time_vr: u32,
    /// What the checks of every get and set read of each variable, indexed by
    /// value reference: a dense table (24 bytes a variable) instead of the
    /// declarations themselves (names, descriptions: 200 bytes and more apart),
    /// so that a call over many references stays in a few cache lines.
    checks: Vec<VarCheck>,
    /// The Real outputs, in declaration order (checked finite after every evaluation).
    real_outputs: Vec<Vr>,
    /// The Real inputs, in declaration order: the only variables with input
    /// derivatives (cleared after every step).
    real_inputs: Vec<Vr>,
}

/// A variable's type, causality, variability and admissible range, as the
/// per-call checks need them ([`Exported::checks`]); the declaration
/// ([`crate::spec::VarSpec`]) still names the variable in every message.
#[derive(Copy, Clone, Debug)]
struct VarCheck {
    ty: VarType,
    causality: Causality,
    variability: Variability,
    /// The declared `min`, or minus infinity.
    min: f64,
    /// The declared `max`, or plus infinity.
    max: f64,
}

impl VarCheck {
    fn of(v: &crate::spec::VarSpec) -> Self {
        VarCheck { ty: v.var_type(), causality: v.causality, variability: v.variability, min: v.min.unwrap_or(f64::NEG_INFINITY), max: v.max.unwrap_or(f64::INFINITY) }
    }

    /// Whether a master may set the variable in `mode`: an input, or a
    /// parameter (a fixed one only before initialization ends).
    #[inline(always)]
    fn may_be_set(&self, mode: Mode) -> bool {
        let settable = matches!(self.causality, Causality::Input | Causality::Parameter);
        let fixed_now = self.causality == Causality::Parameter
            && self.variability == Variability::Fixed
            && matches!(mode, Mode::StepComplete | Mode::Terminated);
        settable && !fixed_now
    }
}

/// The exported description of unit type `U`, computed on first use.
pub fn exported<U: Unit>() -> &'static Exported {
    static TABLE: OnceLock<Mutex<HashMap<TypeId, &'static Exported>>> = OnceLock::new();
    let table = TABLE.get_or_init(|| Mutex::new(HashMap::new()));
    let mut t = table.lock().unwrap_or_else(|p| p.into_inner());
    t.entry(TypeId::of::<U>()).or_insert_with(|| {
        let spec = U::spec();
        let invalid = |e: String| (format!("<!-- invalid unit declaration: {e} -->"), format!("invalid: {e}"));
        // each description written once, its GUID or token with it
        let (xml, guid) = crate::xml::model_description_and_guid(&spec).unwrap_or_else(invalid);
        let (xml3, token3) = crate::xml::model_description_fmi3_and_token(&spec).unwrap_or_else(invalid);
        Box::leak(Box::new(Exported {
            guid_c: CString::new(guid.clone()).unwrap_or_default(),
            xml: CString::new(xml.replace('\0', "")).unwrap_or_default(),
            xml3: CString::new(xml3.replace('\0', "")).unwrap_or_default(),
            token3,
            time_vr: crate::xml::time_value_reference(&spec),
            checks: spec.variables.iter().map(VarCheck::of).collect(),
            real_outputs: spec.variables.iter().filter(|v| v.causality == Causality::Output && v.var_type() == VarType::Real).map(|v| v.vr).collect(),
            real_inputs: spec.variables.iter().filter(|v| v.causality == Causality::Input && v.var_type() == VarType::Real).map(|v| v.vr).collect(),
            spec,
            guid,
        }))
    })
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum Mode {
    Instantiated,
    Initialization,
    StepComplete,
    /// FMI 3.0 intermediate update mode: inside `fmi3DoStep`, while the
    /// importer sets the interpolated inputs at an intermediate time.
    IntermediateUpdate,
    Terminated,
    Error,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::Instantiated => "instantiated",
            Mode::Initialization => "initialization mode",
            Mode::StepComplete => "initialized (stepping)",
            Mode::IntermediateUpdate => "intermediate update mode",
            Mode::Terminated => "terminated",
            Mode::Error => "error",
        }
    }
}

/// Everything an FMU state holds: the unit, its variables and the shell's own state.
#[derive(Serialize, Deserialize)]
#[serde(bound = "U: Unit")]
struct Snapshot<U: Unit> {
    mode: Mode,
    time: f64,
    store: Store,
    unit: Option<U>,
    outputs_stale: bool,
    params_changed: bool,
    terminated_by_unit: bool,
}

impl<U: Unit> Clone for Snapshot<U> {
    fn clone(&self) -> Self {
        Snapshot {
            mode: self.mode,
            time: self.time,
            store: self.store.clone(),
            unit: self.unit.clone(),
            outputs_stale: self.outputs_stale,
            params_changed: self.params_changed,
            terminated_by_unit: self.terminated_by_unit,
        }
    }

    /// Field by field, so that a state overwritten every step (`fmi2GetFMUstate`
    /// on an existing state) reuses its buffers instead of reallocating them.
    fn clone_from(&mut self, src: &Self) {
        self.mode = src.mode;
        self.time = src.time;
        self.store.clone_from(&src.store);
        self.unit.clone_from(&src.unit);
        self.outputs_stale = src.outputs_stale;
        self.params_changed = src.params_changed;
        self.terminated_by_unit = src.terminated_by_unit;
    }
}

#[derive(Serialize, Deserialize)]
#[serde(bound = "U: Unit")]
struct SerializedState<U: Unit> {
    guid: String,
    snapshot: Snapshot<U>,
}

/// Which version's functions an instance answers: that of the function that instantiated it.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Api {
    /// `fmi2Instantiate`.
    Fmi2,
    /// `fmi3InstantiateCoSimulation`.
    Fmi3,
}

impl Api {
    fn prefix(self) -> &'static str {
        match self {
            Api::Fmi2 => "fmi2",
            Api::Fmi3 => "fmi3",
        }
    }
}

/// The master's logger: FMI 2.0's is printf-like with the instance name, FMI 3.0's takes plain text.
#[derive(Copy, Clone)]
enum Logger {
    None,
    Fmi2(fmi2CallbackLogger),
    Fmi3(sys3::fmi3LogMessageCallback),
}

// The status codes of both versions are the same integers, so one set serves both.
const _: () = assert!(
    FMI2_OK == sys3::FMI3_OK
        && FMI2_WARNING == sys3::FMI3_WARNING
        && FMI2_DISCARD == sys3::FMI3_DISCARD
        && FMI2_ERROR == sys3::FMI3_ERROR
        && FMI2_FATAL == sys3::FMI3_FATAL
);

/// One FMU instance.
struct Instance<U: Unit> {
    exported: &'static Exported,
    api: Api,
    name: CString,
    logger: Logger,
    /// `componentEnvironment` as an integer: only ever handed back to the logger.
    env: usize,
    logging_on: bool,
    stop_time: Option<f64>,
    ctx: Ctx,
    now: Snapshot<U>,
    states: IdMap<Snapshot<U>>,
    serialized_cache: Option<(usize, Vec<u8>)>,
    strings_out: Vec<CString>,
    /// Messages of the running call, for the logger once the call is over ([`Instance::log`]).
    pending_logs: Vec<(fmi2Status, &'static CStr, String)>,
    /// FMI 3.0: the importer's intermediate-update callback (`env` is its environment).
    intermediate_update: Option<sys3::fmi3IntermediateUpdateCallback>,
}

// `Vr` is `#[repr(transparent)]` over `u32`, and `c_uint` is `u32`: a C array
// of value references is a `[Vr]` (`as_value_references`).
const _: () = assert!(
    std::mem::size_of::<Vr>() == std::mem::size_of::<c_uint>() && std::mem::align_of::<Vr>() == std::mem::align_of::<c_uint>()
);

/// The caller's value references as the [`Vr`]s a unit takes, without a copy.
fn as_value_references(refs: &[c_uint]) -> &[Vr] {
    // SAFETY: `Vr` is `#[repr(transparent)]` over `u32` (spec.rs) and `c_uint` is `u32`
    // (size and alignment asserted above), so the memory of `refs` is a valid `[Vr]`
    // of the same length, borrowed for the same lifetime; every bit pattern is a `Vr`.
    unsafe { std::slice::from_raw_parts(refs.as_ptr().cast::<Vr>(), refs.len()) }
}

// SAFETY-free plumbing: the registries below hold instances behind ids.
static INSTANCES: OnceLock<RwLock<IdMap<Arc<dyn Any + Send + Sync>>>> = OnceLock::new();

/// A map keyed by the ids this module hands out (instances, FMU states), hashed by one
/// multiplication: every FMI call looks its instance up, and SipHash of a `usize` cost
/// more than the rest of a cheap call (the ids are ours, not an attacker's).
type IdMap<V> = HashMap<usize, V, std::hash::BuildHasherDefault<IdHasher>>;

/// The hasher of [`IdMap`]: Fibonacci hashing of the id, folded so that the high bits
/// (hashbrown's control bytes) and the low bits (its buckets) both vary.
#[derive(Default)]
struct IdHasher(u64);

impl std::hash::Hasher for IdHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(self.0.rotate_left(8) ^ b as u64);
        }
    }
    fn write_usize(&mut self, id: usize) {
        self.write_u64(id as u64);
    }
    fn write_u64(&mut self, x: u64) {
        let h = (x ^ self.0).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 = h ^ (h >> 29);
    }
}
static NEXT_ID: AtomicUsize = AtomicUsize::new(0x1000);

fn instances() -> &'static RwLock<IdMap<Arc<dyn Any + Send + Sync>>> {
    INSTANCES.get_or_init(|| RwLock::new(IdMap::default()))
}

fn next_id() -> usize {
    // Ids step by 16 so they look like aligned pointers to tools that check.
    NEXT_ID.fetch_add(16, Ordering::Relaxed)
}

type CallResult = Result<fmi2Status, String>;

impl<U: Unit> Instance<U> {
    fn spec(&self) -> &'static ModelSpec {
        &self.exported.spec
    }

    /// Log a message: kept with the instance and passed to the master's logger
    /// when the call ends, after the instance and the registry are unlocked
    /// ([`with_instance`]), so that a logger calling back into this FMU (any
    /// instance, even `fmi2FreeInstance`) cannot deadlock.
    fn log(&mut self, status: fmi2Status, category: &'static CStr, message: &str) {
        if status == FMI2_OK && !self.logging_on {
            return;
        }
        self.pending_logs.push((status, category, message.to_string()));
    }

    /// Pass a message to the master's logger now (unregistered instances, and the
    /// messages [`Instance::log`] kept, once the call is over).
    fn emit(&self, status: fmi2Status, category: &CStr, message: &str) {
        emit(self.logger, self.env, &self.name, status, category, message);
    }
}

/// Pass `message` to `logger` (of instance `name`, environment `env`).
fn emit(logger: Logger, env: usize, name: &CStr, status: fmi2Status, category: &CStr, message: &str) {
    match logger {
        Logger::None => {}
        Logger::Fmi2(logger) => {
            // The logger formats like printf: escape '%' and drop NULs.
            let text = CString::new(message.replace('\0', "").replace('%', "%%")).unwrap_or_default();
            // SAFETY: `logger` is the master's fmi2CallbackLogger; all pointers are valid
            // NUL-terminated strings for the duration of the call, and the format string
            // contains no conversion specifiers, so no variadic arguments are read.
            unsafe { logger(env as *mut c_void, name.as_ptr(), status, category.as_ptr(), text.as_ptr()) };
        }
        Logger::Fmi3(logger) => {
            // Plain text; the instance name leads the message, as FMI 3.0's callback has no argument for it.
            let text = format!("{}: {message}", name.to_string_lossy());
            let text = CString::new(text.replace('\0', "")).unwrap_or_default();
            // SAFETY: `logger` is the master's fmi3LogMessageCallback (not variadic); both
            // strings are valid and NUL-terminated for the duration of the call.
            unsafe { logger(env as *mut c_void, status, category.as_ptr(), text.as_ptr()) };
        }
    }
}

impl<U: Unit> Instance<U> {
    /// Forward what the unit logged; `Warning` if it warned. Most calls log
    /// nothing: that case is one length test, inlined into every call.
    #[inline(always)]
    fn flush_unit_messages(&mut self, status: fmi2Status) -> fmi2Status {
        if !self.ctx.has_messages() {
            return status;
        }
        self.forward_unit_messages(status)
    }

    /// The body of [`Instance::flush_unit_messages`] when the unit logged.
    #[cold]
    #[inline(never)]
    fn forward_unit_messages(&mut self, status: fmi2Status) -> fmi2Status {
        let mut status = status;
        for (level, msg) in self.ctx.take_messages() {
            match level {
                LogLevel::Info => self.log(FMI2_OK, c"logInfo", &msg),
                LogLevel::Warning => {
                    self.log(FMI2_WARNING, c"logStatusWarning", &msg);
                    if status == FMI2_OK {
                        status = FMI2_WARNING;
                    }
                }
                LogLevel::Error => self.log(FMI2_ERROR, c"logStatusError", &msg),
            }
        }
        status
    }

    // The checks below are made on every element of every call: each is a few
    // comparisons on the dense table, inlined into the call, and the message
    // of a refusal is written by a separate, cold function (`#[cold]`), so
    // that formatting code does not sit in the loops.

    #[inline(always)]
    fn require_mode(&self, func: &str, allowed: &[Mode]) -> Result<(), String> {
        if allowed.contains(&self.now.mode) {
            Ok(())
        } else {
            Err(self.wrong_mode(func))
        }
    }

    #[cold]
    #[inline(never)]
    fn wrong_mode(&self, func: &str) -> String {
        format!("{func} is not allowed in state `{}`", self.now.mode.name())
    }

    /// The checks' entry of variable `vr` (which must exist).
    #[inline(always)]
    fn checks(&self, vr: Vr) -> &'static VarCheck {
        &self.exported.checks[vr.index()]
    }

    #[inline(always)]
    fn check_var(&self, vr: c_uint, ty: VarType) -> Result<Vr, String> {
        match self.exported.checks.get(vr as usize) {
            Some(c) if c.ty == ty => Ok(Vr(vr)),
            _ => Err(self.wrong_var(vr, ty)),
        }
    }

    /// Why `vr` is not a variable of type `ty`: the messages name the variable from its declaration.
    #[cold]
    #[inline(never)]
    fn wrong_var(&self, vr: c_uint, ty: VarType) -> String {
        let spec = self.spec();
        match spec.var(Vr(vr)) {
            None => format!("unknown value reference {vr} (this FMU has 0..{})", spec.variables.len()),
            Some(v) => format!("value reference {vr} is `{}`, a {} variable, not {ty}", v.name, v.var_type()),
        }
    }

    /// The causality of variable `vr` (which must exist).
    #[inline(always)]
    fn causality(&self, vr: Vr) -> Causality {
        self.checks(vr).causality
    }

    fn check_settable(&self, vr: Vr) -> Result<(), String> {
        let c = self.checks(vr);
        if c.may_be_set(self.now.mode) {
            return Ok(());
        }
        Err(self.not_settable(vr, matches!(c.causality, Causality::Input | Causality::Parameter)))
    }

    #[cold]
    #[inline(never)]
    fn not_settable(&self, vr: Vr, settable: bool) -> String {
        let v = &self.spec().variables[vr.index()];
        if !settable {
            return format!("`{}` is an {} and cannot be set", v.name, v.causality.as_str());
        }
        format!("parameter `{}` is fixed after initialization", v.name)
    }

    /// A Real value a master sets must be finite and inside the declared `[min, max]`.
    #[inline(always)]
    fn check_real_value(&self, vr: Vr, x: f64) -> Result<(), String> {
        let c = self.checks(vr);
        // (x finite: below minus infinity or above plus infinity it never is)
        if x.is_finite() && !(x < c.min) && !(x > c.max) {
            return Ok(());
        }
        Err(self.real_refused(vr, x))
    }

    #[cold]
    #[inline(never)]
    fn real_refused(&self, vr: Vr, x: f64) -> String {
        let c = self.checks(vr);
        let v = &self.spec().variables[vr.index()];
        if !x.is_finite() {
            return format!("`{}` = {x} is not finite", v.name);
        }
        format!("`{}` = {x} is outside [{}, {}]", v.name, c.min, c.max)
    }

    #[inline(always)]
    fn mark_set(&mut self, vr: Vr) {
        self.now.outputs_stale = true;
        if self.causality(vr) == Causality::Parameter {
            self.now.params_changed = true;
        }
    }

    fn check_outputs_finite(&self) -> Result<(), UnitError> {
        let spec = self.spec();
        if spec.allow_non_finite_outputs {
            return Ok(());
        }
        // over the Real outputs' value references (a short dense list, not the declarations)
        for &vr in &self.exported.real_outputs {
            let x = self.now.store.real(vr);
            if !x.is_finite() {
                return Err(UnitError::NonFinite { name: spec.variables[vr.index()].name.clone(), value: x, time: self.now.time });
            }
        }
        Ok(())
    }

    /// Build the unit from the current parameters (initialization mode).
    fn rebuild(&mut self) -> Result<(), UnitError> {
        self.now.unit = None;
        let unit = U::new(&self.now.store, &mut self.ctx)?;
        self.now.unit = Some(unit);
        self.now.params_changed = false;
        self.now.outputs_stale = true;
        Ok(())
    }

    /// Make the outputs current: rebuild (initialization mode, parameters
    /// changed), apply tunable changes, recompute after inputs were set.
    fn refresh_outputs(&mut self) -> Result<(), UnitError> {
        if self.now.mode == Mode::Initialization && (self.now.params_changed || self.now.unit.is_none()) {
            self.rebuild()?;
        }
        if self.now.params_changed && self.now.mode == Mode::StepComplete {
            if let Some(u) = self.now.unit.as_mut() {
                u.tunable_changed(&self.now.store, &mut self.ctx)?;
            }
            self.now.params_changed = false;
        }
        if self.now.outputs_stale {
            if let Some(u) = self.now.unit.as_mut() {
                u.compute_outputs(self.now.time, &mut self.now.store, &mut self.ctx)?;
                self.now.outputs_stale = false;
                self.check_outputs_finite()?;
            }
        }
        Ok(())
    }
}

fn panic_message(p: &(dyn Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

/// Run `f` on the instance behind `c`: lookup, lock, check the version, catch panics, log errors.
///
/// The registry stays read-locked for the call (instead of a clone of the
/// instance's `Arc`: two atomic operations fewer a call, of the six a call
/// made); `fmi2FreeInstance` and instantiation wait for running calls. No
/// master code runs under the locks: the messages of the call are passed to
/// the logger after both are released.
fn with_instance<U: Unit>(c: *mut c_void, api: Api, func: &'static str, f: impl FnOnce(&mut Instance<U>) -> CallResult) -> fmi2Status {
    let map = instances().read().unwrap_or_else(|p| p.into_inner());
    let Some(inst) = map.get(&(c as usize)).and_then(|any| any.downcast_ref::<Mutex<Instance<U>>>()) else {
        drop(map);
        eprintln!("{func}: {c:p} is not a live instance of this FMU (never instantiated, or already freed)");
        return FMI2_ERROR;
    };
    let mut guard = match inst.try_lock() {
        Ok(g) => g,
        Err(TryLockError::Poisoned(p)) => p.into_inner(),
        Err(TryLockError::WouldBlock) => {
            eprintln!("{func}: instance {c:p} is being called from another thread at the same time");
            return FMI2_ERROR;
        }
    };
    let status = call_locked(&mut guard, api, func, f);
    if guard.pending_logs.is_empty() {
        return status;
    }
    let pending = std::mem::take(&mut guard.pending_logs);
    let (logger, env, name) = (guard.logger, guard.env, guard.name.clone());
    drop(guard);
    drop(map);
    for (level, category, message) in pending {
        emit(logger, env, &name, level, category, &message);
    }
    status
}

/// The body of [`with_instance`] on the locked instance.
fn call_locked<U: Unit>(guard: &mut Instance<U>, api: Api, func: &'static str, f: impl FnOnce(&mut Instance<U>) -> CallResult) -> fmi2Status {
    if guard.api != api {
        let msg = format!("{func}: this instance was instantiated through FMI {} and answers only {}* functions", match guard.api { Api::Fmi2 => "2.0", Api::Fmi3 => "3.0" }, guard.api.prefix());
        guard.log(FMI2_ERROR, c"logStatusError", &msg);
        return FMI2_ERROR;
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| f(guard)));
    match outcome {
        Ok(Ok(status)) => guard.flush_unit_messages(status),
        Ok(Err(msg)) => {
            guard.flush_unit_messages(FMI2_OK);
            guard.log(FMI2_ERROR, c"logStatusError", &format!("{func}: {msg}"));
            FMI2_ERROR
        }
        Err(panic) => {
            guard.now.mode = Mode::Error;
            guard.flush_unit_messages(FMI2_OK);
            guard.log(FMI2_ERROR, c"logStatusError", &format!("{func}: the unit panicked: {}", panic_message(&*panic)));
            FMI2_ERROR
        }
    }
}

/// Build a slice from a C array, refusing null when `n > 0`.
///
/// # Safety
/// When non-null, `ptr` must point to `n` valid elements (the FMI calling convention).
unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(format!("{what} is a null pointer with {n} elements"));
    }
    // SAFETY: non-null and, by the FMI calling convention, valid for n elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// # Safety
/// As [`slice`], for writing.
unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(format!("{what} is a null pointer with {n} elements"));
    }
    // SAFETY: non-null and, by the FMI calling convention, valid for n writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// # Safety
/// `s` must be null or a valid NUL-terminated string.
unsafe fn c_str(s: *const c_char) -> Option<String> {
    if s.is_null() {
        None
    } else {
        // SAFETY: non-null, NUL-terminated by the caller's contract.
        Some(unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
    }
}

/// `file:///a/b%20c` -> `/a/b c` (the one decoder, shared with the importer: [`fmi_schema::uri`]).
pub use fmi_schema::uri::file_uri_to_path;

/// The six FMU-state functions of one version, each one call into the body
/// both versions share (`get_fmu_state`, ...): the Rust names, the C names
/// for messages, and the version's byte type of a serialized state
/// (`fmi2Byte` is a C `char`, `fmi3Byte` a `uint8_t`).
macro_rules! fmu_state_functions {
    ($api:expr, $byte:ty; $get:ident $get_c:literal, $set:ident $set_c:literal, $free:ident $free_c:literal,
     $size:ident $size_c:literal, $ser:ident $ser_c:literal, $de:ident $de_c:literal) => {
        #[doc = concat!("`", $get_c, "`: a new state, or overwrite `*state` if it is one of this instance's.\n\n# Safety\n`state` valid or null.")]
        pub unsafe fn $get<U: Unit>(c: *mut c_void, state: *mut *mut c_void) -> fmi2Status {
            // SAFETY: the caller's contract, passed on.
            unsafe { get_fmu_state::<U>(c, state, $api, $get_c) }
        }

        #[doc = concat!("`", $set_c, "`.")]
        pub fn $set<U: Unit>(c: *mut c_void, state: *mut c_void) -> fmi2Status {
            set_fmu_state::<U>(c, state, $api, $set_c)
        }

        #[doc = concat!("`", $free_c, "`: null is accepted and ignored.\n\n# Safety\n`state` valid or null.")]
        pub unsafe fn $free<U: Unit>(c: *mut c_void, state: *mut *mut c_void) -> fmi2Status {
            // SAFETY: the caller's contract, passed on.
            unsafe { free_fmu_state::<U>(c, state, $api, $free_c) }
        }

        #[doc = concat!("`", $size_c, "`.\n\n# Safety\n`size` valid or null.")]
        pub unsafe fn $size<U: Unit>(c: *mut c_void, state: *mut c_void, size: *mut usize) -> fmi2Status {
            // SAFETY: the caller's contract, passed on.
            unsafe { serialized_fmu_state_size::<U>(c, state, size, $api, $size_c) }
        }

        #[doc = concat!("`", $ser_c, "`.\n\n# Safety\n`bytes` valid for `size` bytes.")]
        pub unsafe fn $ser<U: Unit>(c: *mut c_void, state: *mut c_void, bytes: *mut $byte, size: usize) -> fmi2Status {
            // SAFETY: the caller's contract, passed on (a byte is a byte in either version).
            unsafe { serialize_fmu_state::<U>(c, state, bytes.cast(), size, $api, $ser_c) }
        }

        #[doc = concat!("`", $de_c, "`: refuses bytes of another FMU or of a different interface.\n\n# Safety\n`bytes` valid for `size` bytes; `state` valid.")]
        pub unsafe fn $de<U: Unit>(c: *mut c_void, bytes: *const $byte, size: usize, state: *mut *mut c_void) -> fmi2Status {
            // SAFETY: the caller's contract, passed on (a byte is a byte in either version).
            unsafe { deserialize_fmu_state::<U>(c, bytes.cast(), size, state, $api, $de_c) }
        }
    };
}

pub mod fmi3;
pub mod values;
use values::Want;

// ---------------------------------------------------------------------------
// The FMI functions. Each `# Safety` is the FMI 2.0 calling convention: array
// arguments valid for the given lengths, strings NUL-terminated.

/// `fmi2Instantiate`.
///
/// # Safety
/// Strings must be null or NUL-terminated; `functions` null or valid.
pub unsafe fn fmi2_instantiate<U: Unit>(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const fmi2CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    instantiate_guarded("fmi2Instantiate", || {
        let exported = exported::<U>();
        // SAFETY: `functions` is null or points to the master's callback struct.
        let (logger, env) = match unsafe { functions.as_ref() } {
            Some(f) => (f.logger.map_or(Logger::None, Logger::Fmi2), f.component_environment as usize),
            None => (Logger::None, 0),
        };
        // SAFETY: strings per the FMI calling convention.
        let name = unsafe { c_str(instance_name) }.unwrap_or_default();
        let mut inst = Instance::<U>::new(Api::Fmi2, &name, logger, env, logging_on != 0);
        let fail = |inst: &Instance<U>, msg: String| inst.refuse("fmi2Instantiate", &msg);
        if let Err(msg) = inst.check_name_and_spec(instance_name.is_null()) {
            return fail(&inst, msg);
        }
        if fmu_type != FMI2_COSIMULATION {
            return fail(&inst, format!("fmuType {fmu_type}: this FMU supports co-simulation (1) only"));
        }
        // SAFETY: per the FMI calling convention.
        match unsafe { c_str(guid) } {
            Some(g) if g == exported.guid => {}
            Some(g) => return fail(&inst, format!("GUID `{g}` does not match this FMU's `{}`", exported.guid)),
            None => return fail(&inst, "fmuGUID is null".into()),
        }
        // SAFETY: per the FMI calling convention.
        if let Some(loc) = unsafe { c_str(resource_location) } {
            inst.ctx.resource_dir = file_uri_to_path(&loc);
        }
        inst.register()
    })
}

/// Run an instantiation function's body `f`: a panic in it is a null instance and a message on stderr.
fn instantiate_guarded(func: &str, f: impl FnOnce() -> *mut c_void) -> *mut c_void {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|p| {
        eprintln!("{func} panicked: {}", panic_message(&*p));
        std::ptr::null_mut()
    })
}

impl<U: Unit> Instance<U> {
    /// A fresh instance in the instantiated state, with the declared start values.
    fn new(api: Api, name: &str, logger: Logger, env: usize, logging_on: bool) -> Self {
        let exported = exported::<U>();
        Instance {
            exported,
            api,
            name: CString::new(name.replace('\0', "")).unwrap_or_default(),
            logger,
            env,
            logging_on,
            stop_time: None,
            ctx: Ctx::new(name),
            now: Snapshot {
                mode: Mode::Instantiated,
                time: 0.0,
                store: Store::from_spec(&exported.spec),
                unit: None,
                outputs_stale: true,
                params_changed: true,
                terminated_by_unit: false,
            },
            states: IdMap::default(),
            serialized_cache: None,
            strings_out: Vec::new(),
            pending_logs: Vec::new(),
            intermediate_update: None,
        }
    }

    /// Log why instantiation fails (on stderr too without a logger); the null instance.
    fn refuse(&self, func: &str, msg: &str) -> *mut c_void {
        self.emit(FMI2_ERROR, c"logStatusError", &format!("{func}: {msg}"));
        if matches!(self.logger, Logger::None) {
            eprintln!("{func} ({}): {msg}", self.spec().model_name);
        }
        std::ptr::null_mut()
    }

    /// The checks of instantiation both versions make: a name, and a valid declaration.
    fn check_name_and_spec(&self, name_is_null: bool) -> Result<(), String> {
        if name_is_null || self.name.as_bytes().is_empty() {
            return Err("instanceName is null or empty".into());
        }
        self.spec().validate().map_err(|e| format!("the unit's declaration is invalid: {e}"))
    }

    /// Enter the instance into the registry; its id is the instance pointer.
    fn register(self) -> *mut c_void {
        let id = next_id();
        let arc: Arc<dyn Any + Send + Sync> = Arc::new(Mutex::new(self));
        instances().write().unwrap_or_else(|p| p.into_inner()).insert(id, arc);
        id as *mut c_void
    }

    /// `fmi2SetupExperiment`, or the experiment part of `fmi3EnterInitializationMode`.
    fn setup_experiment(&mut self, tolerance: Option<f64>, start_time: f64, stop_time: Option<f64>) -> Result<(), String> {
        if !start_time.is_finite() {
            return Err(format!("startTime {start_time} is not finite"));
        }
        if let Some(stop) = stop_time {
            if !(stop >= start_time) {
                return Err(format!("stopTime {stop} is before startTime {start_time}"));
            }
        }
        self.ctx.tolerance = tolerance;
        self.ctx.start_time = start_time;
        self.now.time = start_time;
        self.stop_time = stop_time;
        Ok(())
    }

    /// Build the unit and enter initialization mode.
    fn enter_initialization(&mut self) -> Result<(), String> {
        self.rebuild().map_err(|e| e.to_string())?;
        self.now.mode = Mode::Initialization;
        Ok(())
    }

    /// Outputs current, then stepping.
    fn exit_initialization(&mut self) -> Result<(), String> {
        self.refresh_outputs().map_err(|e| e.to_string())?;
        self.now.mode = Mode::StepComplete;
        Ok(())
    }

    /// Back to the instantiated state with the declared start values (FMU states are kept).
    fn reset(&mut self) {
        self.now = Snapshot {
            mode: Mode::Instantiated,
            time: self.ctx.start_time,
            store: Store::from_spec(self.spec()),
            unit: None,
            outputs_stale: true,
            params_changed: true,
            terminated_by_unit: false,
        };
    }
}

/// `fmi2FreeInstance`: frees the instance and all its FMU states. Unknown pointers are ignored.
pub fn fmi2_free_instance<U: Unit>(c: *mut c_void) {
    let removed = instances().write().unwrap_or_else(|p| p.into_inner()).remove(&(c as usize));
    drop(removed);
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// `categories` valid for `n` strings.
pub unsafe fn fmi2_set_debug_logging<U: Unit>(c: *mut c_void, on: c_int, n: usize, categories: *const *const c_char) -> fmi2Status {
    // SAFETY: the caller's contract, passed on.
    unsafe { set_debug_logging::<U>(c, Api::Fmi2, "fmi2SetDebugLogging", on != 0, n, categories) }
}

/// `fmi2SetDebugLogging` and `fmi3SetDebugLogging`: every category must be a string.
///
/// # Safety
/// `categories` valid for `n` strings.
unsafe fn set_debug_logging<U: Unit>(c: *mut c_void, api: Api, func: &'static str, on: bool, n: usize, categories: *const *const c_char) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        // SAFETY: per the FMI calling convention.
        let cats = unsafe { slice(categories, n, "categories") }?;
        // SAFETY: each category is a NUL-terminated string.
        if cats.iter().any(|&cat| unsafe { c_str(cat) }.is_none()) {
            return Err("a log category is a null pointer".into());
        }
        inst.logging_on = on;
        Ok(FMI2_OK)
    })
}

/// `fmi2SetupExperiment`.
pub fn fmi2_setup_experiment<U: Unit>(
    c: *mut c_void,
    tolerance_defined: c_int,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: c_int,
    stop_time: f64,
) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi2, "fmi2SetupExperiment", |inst| {
        inst.require_mode("fmi2SetupExperiment", &[Mode::Instantiated])?;
        inst.setup_experiment((tolerance_defined != 0).then_some(tolerance), start_time, (stop_time_defined != 0).then_some(stop_time))?;
        Ok(FMI2_OK)
    })
}

/// `fmi2EnterInitializationMode`: builds the unit from its parameters.
pub fn fmi2_enter_initialization_mode<U: Unit>(c: *mut c_void) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi2, "fmi2EnterInitializationMode", |inst| {
        inst.require_mode("fmi2EnterInitializationMode", &[Mode::Instantiated])?;
        inst.enter_initialization()?;
        Ok(FMI2_OK)
    })
}

/// `fmi2ExitInitializationMode`.
pub fn fmi2_exit_initialization_mode<U: Unit>(c: *mut c_void) -> fmi2Status {
    exit_initialization_mode::<U>(c, Api::Fmi2, "fmi2ExitInitializationMode")
}

/// `fmi2ExitInitializationMode` and `fmi3ExitInitializationMode` (straight to step mode: no event mode).
fn exit_initialization_mode<U: Unit>(c: *mut c_void, api: Api, func: &'static str) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        inst.require_mode(func, &[Mode::Initialization])?;
        inst.exit_initialization()?;
        Ok(FMI2_OK)
    })
}

/// `fmi2Terminate`.
pub fn fmi2_terminate<U: Unit>(c: *mut c_void) -> fmi2Status {
    terminate::<U>(c, Api::Fmi2, "fmi2Terminate")
}

/// `fmi2Terminate` and `fmi3Terminate`.
fn terminate<U: Unit>(c: *mut c_void, api: Api, func: &'static str) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        inst.require_mode(func, &[Mode::StepComplete, Mode::Error])?;
        inst.now.mode = Mode::Terminated;
        Ok(FMI2_OK)
    })
}

/// `fmi2Reset`: back to the instantiated state with the declared start values (FMU states are kept).
pub fn fmi2_reset<U: Unit>(c: *mut c_void) -> fmi2Status {
    reset::<U>(c, Api::Fmi2, "fmi2Reset")
}

/// `fmi2Reset` and `fmi3Reset`.
fn reset<U: Unit>(c: *mut c_void, api: Api, func: &'static str) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        inst.reset();
        Ok(FMI2_OK)
    })
}

/// The FMI 2.0 getters and setters of one base type over the shared bodies of [`values`].
macro_rules! fmi2_get_set {
    ($($get:ident $get_c:literal, $set:ident $set_c:literal: $ty:ident $c:ty, $read:expr, $value:expr;)+) => {$(
        #[doc = concat!("`", $get_c, "`.\n\n# Safety\n`vr` and `value` valid for `nvr` elements.")]
        pub unsafe fn $get<U: Unit>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *mut $c) -> fmi2Status {
            // SAFETY: the caller's contract, passed on.
            unsafe { values::get_values::<U, $c>(c, $get_c, Want::Fmi2(VarType::$ty), vr, nvr, value, nvr, $read) }
        }

        #[doc = concat!("`", $set_c, "`: all values are checked before any is written.\n\n# Safety\n`vr` and `value` valid for `nvr` elements.")]
        pub unsafe fn $set<U: Unit>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *const $c) -> fmi2Status {
            // SAFETY: the caller's contract, passed on.
            unsafe { values::set_values::<U, $c>(c, $set_c, Want::Fmi2(VarType::$ty), vr, nvr, value, nvr, $value) }
        }
    )+};
}

fmi2_get_set! {
    fmi2_get_real "fmi2GetReal", fmi2_set_real "fmi2SetReal": Real f64, values::read_float64, values::value_float64;
    fmi2_get_integer "fmi2GetInteger", fmi2_set_integer "fmi2SetInteger": Integer c_int, values::read_int32, values::value_int32;
    fmi2_get_boolean "fmi2GetBoolean", fmi2_set_boolean "fmi2SetBoolean": Boolean c_int, values::read_boolean_int, values::value_boolean;
}

/// `fmi2GetString`: the strings stay valid until the next call on this instance's strings.
///
/// # Safety
/// `vr` and `value` valid for `nvr` elements.
pub unsafe fn fmi2_get_string<U: Unit>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *mut *const c_char) -> fmi2Status {
    // SAFETY: the caller's contract, passed on.
    unsafe { values::get_strings::<U>(c, "fmi2GetString", Want::Fmi2(VarType::String), vr, nvr, value, nvr) }
}

/// `fmi2SetString`.
///
/// # Safety
/// `vr` and `value` valid for `nvr` elements, each string NUL-terminated.
pub unsafe fn fmi2_set_string<U: Unit>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *const *const c_char) -> fmi2Status {
    // SAFETY: the caller's contract, passed on.
    unsafe { values::set_values::<U, *const c_char>(c, "fmi2SetString", Want::Fmi2(VarType::String), vr, nvr, value, nvr, values::value_string) }
}

/// How a step ended, for the version-specific status: [`Stepped::Discarded`]
/// leaves the time where it was, [`Stepped::Terminated`] advanced it and no
/// further steps are allowed.
enum Stepped {
    Completed,
    Discarded,
    Terminated,
}

impl<U: Unit> Instance<U> {
    /// One communication step from `t` (which must be the instance's time) by `h`.
    fn step(&mut self, func: &str, t: f64, h: f64) -> Result<Stepped, String> {
        self.require_mode(func, &[Mode::StepComplete])?;
        if self.now.terminated_by_unit {
            return Err("the unit asked to terminate; no further steps".into());
        }
        if !(h > 0.0) || !h.is_finite() {
            return Err(format!("communicationStepSize {h} must be positive and finite"));
        }
        let tol = 1e-9 * t.abs().max(1.0);
        if !t.is_finite() || (t - self.now.time).abs() > tol {
            return Err(format!("currentCommunicationPoint {t} does not match the unit's time {}", self.now.time));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(format!("step to {} goes beyond the stop time {stop}", t + h));
            }
        }
        // Inputs set since the last step, or tunable parameters, may change outputs used as step start.
        if self.now.params_changed {
            self.refresh_outputs().map_err(|e| e.to_string())?;
        }
        let time = self.now.time;
        let Some(unit) = self.now.unit.as_mut() else {
            return Err("the unit was not built (initialization failed)".into());
        };
        let result = unit.do_step(time, h, &mut self.now.store, &mut self.ctx);
        // (only Real inputs are ever given derivatives: `fmi2SetRealInputDerivatives`
        // and FMI 3.0's intermediate update accept no other variable)
        self.now.store.clear_input_derivatives_of(&self.exported.real_inputs);
        match result {
            Ok(StepOutcome::Completed) => {
                self.now.time = t + h;
                self.now.outputs_stale = false;
                if let Err(e) = self.check_outputs_finite() {
                    self.now.mode = Mode::Error;
                    return Err(e.to_string());
                }
                Ok(Stepped::Completed)
            }
            Ok(StepOutcome::CompletedOutputsPending) => {
                // Outputs are computed (and checked finite) when next read.
                self.now.time = t + h;
                self.now.outputs_stale = true;
                Ok(Stepped::Completed)
            }
            Ok(StepOutcome::Discard(why)) => {
                self.log(FMI2_DISCARD, c"logStatusDiscard", &format!("{func} from t = {t} with h = {h} discarded: {why}"));
                Ok(Stepped::Discarded)
            }
            Ok(StepOutcome::Terminate(why)) => {
                self.now.time = t + h;
                self.now.terminated_by_unit = true;
                self.log(FMI2_DISCARD, c"logStatusDiscard", &format!("the unit asks to terminate at t = {}: {why}", t + h));
                Ok(Stepped::Terminated)
            }
            Err(e) => {
                self.now.mode = Mode::Error;
                Err(format!("step from t = {t} with h = {h} failed: {e}"))
            }
        }
    }
}

/// `fmi2DoStep`: a discarded step and a unit's request to terminate are `fmi2Discard`
/// (the latter with `fmi2Terminated` true in `fmi2GetBooleanStatus`).
pub fn fmi2_do_step<U: Unit>(c: *mut c_void, t: f64, h: f64, _no_set_prior: c_int) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi2, "fmi2DoStep", |inst| {
        Ok(match inst.step("fmi2DoStep", t, h)? {
            Stepped::Completed => FMI2_OK,
            Stepped::Discarded | Stepped::Terminated => FMI2_DISCARD,
        })
    })
}

/// `fmi2CancelStep`: steps are never asynchronous, so there is nothing to cancel.
pub fn fmi2_cancel_step<U: Unit>(c: *mut c_void) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi2, "fmi2CancelStep", |_| Err("steps run synchronously; there is no pending step to cancel".into()))
}

/// `fmi2GetStatus`: no asynchronous steps, so only answered with an error.
///
/// # Safety
/// `value` valid or null.
pub unsafe fn fmi2_get_status<U: Unit>(c: *mut c_void, kind: c_int, _value: *mut fmi2Status) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi2, "fmi2GetStatus", |_| Err(format!("status kind {kind} is not available: steps run synchronously")))
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
///
/// # Safety
/// `value` valid or null.
pub unsafe fn fmi2_get_real_status<U: Unit>(c: *mut c_void, kind: c_int, value: *mut f64) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi2, "fmi2GetRealStatus", |inst| {
        // SAFETY: per the FMI calling convention.
        let out = unsafe { slice_mut(value, 1, "value") }?;
        match kind {
            FMI2_LAST_SUCCESSFUL_TIME => {
                out[0] = inst.now.time;
                Ok(FMI2_OK)
            }
            _ => Err(format!("status kind {kind} has no Real value")),
        }
    })
}

/// `fmi2GetIntegerStatus`: none available.
pub fn fmi2_get_integer_status<U: Unit>(c: *mut c_void, kind: c_int) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi2, "fmi2GetIntegerStatus", |_| Err(format!("status kind {kind} has no Integer value")))
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated`.
///
/// # Safety
/// `value` valid or null.
pub unsafe fn fmi2_get_boolean_status<U: Unit>(c: *mut c_void, kind: c_int, value: *mut c_int) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi2, "fmi2GetBooleanStatus", |inst| {
        // SAFETY: per the FMI calling convention.
        let out = unsafe { slice_mut(value, 1, "value") }?;
        match kind {
            FMI2_TERMINATED => {
                out[0] = inst.now.terminated_by_unit as c_int;
                Ok(FMI2_OK)
            }
            _ => Err(format!("status kind {kind} has no Boolean value")),
        }
    })
}

/// `fmi2GetStringStatus`: none available.
pub fn fmi2_get_string_status<U: Unit>(c: *mut c_void, kind: c_int) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi2, "fmi2GetStringStatus", |_| Err(format!("status kind {kind} has no String value")))
}

/// `fmi2SetRealInputDerivatives`.
///
/// # Safety
/// Arrays valid for `nvr` elements.
pub unsafe fn fmi2_set_real_input_derivatives<U: Unit>(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    order: *const c_int,
    value: *const f64,
) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi2, "fmi2SetRealInputDerivatives", |inst| {
        inst.require_mode("fmi2SetRealInputDerivatives", &[Mode::Initialization, Mode::StepComplete])?;
        if !inst.spec().capabilities.can_interpolate_inputs {
            return Err("this FMU does not declare canInterpolateInputs".into());
        }
        // SAFETY: per the FMI calling convention.
        let (vrs, ords, vals) = unsafe { (slice(vr, nvr, "vr")?, slice(order, nvr, "order")?, slice(value, nvr, "value")?) };
        // Every element checked (on the dense table; the declaration only for a message), then written.
        for ((&r, &k), &x) in vrs.iter().zip(ords).zip(vals) {
            let r = inst.check_var(r, VarType::Real)?;
            let input = inst.causality(r) == Causality::Input;
            let order_ok = (1..=crate::unit::MAX_INPUT_DERIVATIVE_ORDER as c_int).contains(&k);
            if !(input && order_ok && x.is_finite()) {
                let v = &inst.spec().variables[r.index()];
                if !input {
                    return Err(format!("`{}` is not an input", v.name));
                }
                if !order_ok {
                    return Err(format!("derivative order {k} for `{}` is outside 1..={}", v.name, crate::unit::MAX_INPUT_DERIVATIVE_ORDER));
                }
                return Err(format!("derivative of `{}` = {x} is not finite", v.name));
            }
        }
        for ((&r, &k), &x) in vrs.iter().zip(ords).zip(vals) {
            inst.now.store.set_input_derivative(Vr(r), k as usize, x);
        }
        Ok(FMI2_OK)
    })
}

/// `fmi2GetRealOutputDerivatives`.
///
/// # Safety
/// Arrays valid for `nvr` elements.
pub unsafe fn fmi2_get_real_output_derivatives<U: Unit>(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    order: *const c_int,
    value: *mut f64,
) -> fmi2Status {
    // SAFETY: the caller's contract, passed on.
    unsafe { get_output_derivatives::<U>(c, vr, nvr, order, value, Ok(()), Api::Fmi2, "fmi2GetRealOutputDerivatives") }
}

/// `fmi2GetRealOutputDerivatives` and `fmi3GetOutputDerivatives`; `sizes` is
/// the caller's verdict on the array sizes (FMI 3.0 passes them), `func` names
/// the C function in messages.
///
/// # Safety
/// As the C functions.
#[allow(clippy::too_many_arguments)]
unsafe fn get_output_derivatives<U: Unit>(
    c: *mut c_void,
    vr: *const c_uint,
    nvr: usize,
    order: *const c_int,
    value: *mut f64,
    sizes: Result<(), String>,
    api: Api,
    func: &'static str,
) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        sizes?;
        inst.require_mode(func, &[Mode::StepComplete, Mode::Terminated])?;
        let max = inst.spec().capabilities.max_output_derivative_order as c_int;
        // SAFETY: per the FMI calling convention.
        let (vrs, ords, out) = unsafe { (slice(vr, nvr, "vr")?, slice(order, nvr, "order")?, slice_mut(value, nvr, "value")?) };
        for ((&r, &k), o) in vrs.iter().zip(ords).zip(out.iter_mut()) {
            let r = inst.check_var(r, VarType::Real)?;
            let v = &inst.spec().variables[r.index()];
            if v.causality != Causality::Output {
                return Err(format!("`{}` is not an output", v.name));
            }
            if k < 1 || k > max {
                return Err(format!("derivative order {k} for `{}` is outside 1..={max} (maxOutputDerivativeOrder)", v.name));
            }
            let unit = inst.now.unit.as_ref().ok_or("the unit was not built")?;
            *o = unit.output_derivative(&inst.now.store, r, k as u32).map_err(|e| e.to_string())?;
        }
        Ok(FMI2_OK)
    })
}

/// `fmi2GetDirectionalDerivative`: unknowns must be outputs, knowns inputs.
///
/// # Safety
/// Arrays valid for their lengths.
pub unsafe fn fmi2_get_directional_derivative<U: Unit>(
    c: *mut c_void,
    unknown: *const c_uint,
    n_unknown: usize,
    known: *const c_uint,
    n_known: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> fmi2Status {
    // SAFETY: the caller's contract, passed on.
    unsafe { get_directional_derivative::<U>(c, unknown, n_unknown, known, n_known, dv_known, dv_unknown, Ok(()), Api::Fmi2, "fmi2GetDirectionalDerivative") }
}

/// `fmi2GetDirectionalDerivative` and `fmi3GetDirectionalDerivative`;
/// `sizes` is the caller's verdict on the array sizes (FMI 3.0 passes them),
/// `func` names the C function in messages.
///
/// # Safety
/// As the C functions.
#[allow(clippy::too_many_arguments)]
unsafe fn get_directional_derivative<U: Unit>(
    c: *mut c_void,
    unknown: *const c_uint,
    n_unknown: usize,
    known: *const c_uint,
    n_known: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
    sizes: Result<(), String>,
    api: Api,
    func: &'static str,
) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        sizes?;
        inst.require_mode(func, &[Mode::Initialization, Mode::StepComplete])?;
        if !inst.spec().capabilities.provides_directional_derivative {
            return Err("this FMU does not provide directional derivatives".into());
        }
        // SAFETY: per the FMI calling convention.
        let (unk, kn, seed, out) = unsafe {
            (
                slice(unknown, n_unknown, "unknowns")?,
                slice(known, n_known, "knowns")?,
                slice(dv_known, n_known, "seed")?,
                slice_mut(dv_unknown, n_unknown, "sensitivity")?,
            )
        };
        for (refs, want) in [(unk, Causality::Output), (kn, Causality::Input)] {
            for &r in refs {
                let r = inst.check_var(r, VarType::Real)?;
                if inst.causality(r) != want {
                    let v = &inst.spec().variables[r.index()];
                    return Err(format!("`{}` is a {} here; expected an {}", v.name, v.causality.as_str(), want.as_str()));
                }
            }
        }
        if let Some(bad) = seed.iter().find(|x| !x.is_finite()) {
            return Err(format!("the seed holds a non-finite value {bad}"));
        }
        inst.refresh_outputs().map_err(|e| e.to_string())?;
        let time = inst.now.time;
        let unit = inst.now.unit.as_mut().ok_or("the unit was not built")?;
        // every reference checked above: the caller's arrays are the unit's `[Vr]`s
        let (unk, kn) = (as_value_references(unk), as_value_references(kn));
        unit.directional_derivative(time, &mut inst.now.store, unk, kn, seed, out, &mut inst.ctx).map_err(|e| e.to_string())?;
        Ok(FMI2_OK)
    })
}

/// `fmi2GetFMUstate` and its FMI 3.0 counterpart; `func` names the C function in messages.
///
/// # Safety
/// As the C function.
unsafe fn get_fmu_state<U: Unit>(c: *mut c_void, state: *mut *mut c_void, api: Api, func: &'static str) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        if !inst.spec().capabilities.can_get_and_set_fmu_state {
            return Err("this FMU cannot get and set its state".into());
        }
        // SAFETY: per the FMI calling convention.
        let slot = unsafe { slice_mut(state, 1, "FMUstate") }?;
        let id = slot[0] as usize;
        match inst.states.get_mut(&id) {
            Some(saved) => saved.clone_from(&inst.now),
            None => {
                let id_new = next_id();
                inst.states.insert(id_new, inst.now.clone());
                slot[0] = id_new as *mut c_void;
            }
        }
        let id = slot[0] as usize;
        if inst.serialized_cache.as_ref().is_some_and(|(k, _)| *k == id) {
            inst.serialized_cache = None;
        }
        Ok(FMI2_OK)
    })
}

/// `fmi2SetFMUstate` and its FMI 3.0 counterpart; `func` names the C function in messages.
fn set_fmu_state<U: Unit>(c: *mut c_void, state: *mut c_void, api: Api, func: &'static str) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        let snap = inst.states.get(&(state as usize)).ok_or_else(|| format!("{state:p} is not an FMU state of this instance"))?;
        // Into the live buffers (a restore equals a fresh clone of the state, bit for bit).
        inst.now.clone_from(snap);
        Ok(FMI2_OK)
    })
}

/// `fmi2FreeFMUstate` and its FMI 3.0 counterpart; `func` names the C function in messages.
///
/// # Safety
/// As the C function.
unsafe fn free_fmu_state<U: Unit>(c: *mut c_void, state: *mut *mut c_void, api: Api, func: &'static str) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        if state.is_null() {
            return Ok(FMI2_OK);
        }
        // SAFETY: per the FMI calling convention.
        let slot = unsafe { slice_mut(state, 1, "FMUstate") }?;
        if slot[0].is_null() {
            return Ok(FMI2_OK);
        }
        let id = slot[0] as usize;
        inst.states.remove(&id).ok_or_else(|| format!("{:p} is not an FMU state of this instance", slot[0]))?;
        if inst.serialized_cache.as_ref().is_some_and(|(k, _)| *k == id) {
            inst.serialized_cache = None;
        }
        slot[0] = std::ptr::null_mut();
        Ok(FMI2_OK)
    })
}

impl<U: Unit> Instance<U> {
    fn serialized(&mut self, id: usize) -> Result<&[u8], String> {
        if !self.spec().capabilities.can_serialize_fmu_state {
            return Err("this FMU cannot serialize its state".into());
        }
        if self.serialized_cache.as_ref().map(|(k, _)| *k) != Some(id) {
            let snap = self.states.get(&id).ok_or_else(|| format!("{:#x} is not an FMU state of this instance", id))?;
            let bytes = postcard::to_stdvec(&SerializedState { guid: self.exported.guid.clone(), snapshot: snap.clone() })
                .map_err(|e| format!("serializing the state failed: {e}"))?;
            self.serialized_cache = Some((id, bytes));
        }
        Ok(&self.serialized_cache.as_ref().expect("just filled").1)
    }
}

/// `fmi2SerializedFMUstateSize` and its FMI 3.0 counterpart; `func` names the C function in messages.
///
/// # Safety
/// As the C function.
unsafe fn serialized_fmu_state_size<U: Unit>(c: *mut c_void, state: *mut c_void, size: *mut usize, api: Api, func: &'static str) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        // SAFETY: per the FMI calling convention.
        let out = unsafe { slice_mut(size, 1, "size") }?;
        out[0] = inst.serialized(state as usize)?.len();
        Ok(FMI2_OK)
    })
}

/// `fmi2SerializeFMUstate` and its FMI 3.0 counterpart; `func` names the C function in messages.
///
/// # Safety
/// As the C function.
unsafe fn serialize_fmu_state<U: Unit>(c: *mut c_void, state: *mut c_void, bytes: *mut u8, size: usize, api: Api, func: &'static str) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        let data = inst.serialized(state as usize)?.to_vec();
        if size < data.len() {
            return Err(format!("buffer of {size} bytes is smaller than the state ({} bytes)", data.len()));
        }
        // SAFETY: per the FMI calling convention.
        let out = unsafe { slice_mut(bytes, data.len(), "serializedState") }?;
        out.copy_from_slice(&data);
        Ok(FMI2_OK)
    })
}

/// `fmi2DeSerializeFMUstate` and its FMI 3.0 counterpart; `func` names the C function in messages.
///
/// # Safety
/// As the C function.
unsafe fn deserialize_fmu_state<U: Unit>(c: *mut c_void, bytes: *const u8, size: usize, state: *mut *mut c_void, api: Api, func: &'static str) -> fmi2Status {
    with_instance::<U>(c, api, func, |inst| {
        if !inst.spec().capabilities.can_serialize_fmu_state {
            return Err("this FMU cannot serialize its state".into());
        }
        // SAFETY: per the FMI calling convention.
        let (data, slot) = unsafe { (slice(bytes, size, "serializedState")?, slice_mut(state, 1, "FMUstate")?) };
        let parsed: SerializedState<U> = postcard::from_bytes(data).map_err(|e| format!("these bytes are not a state of this FMU: {e}"))?;
        if parsed.guid != inst.exported.guid {
            return Err(format!("the state belongs to an FMU with GUID {}, not {}", parsed.guid, inst.exported.guid));
        }
        if Store::from_spec(inst.spec()).shape() != parsed.snapshot.store.shape() {
            return Err("the state does not fit this FMU's variables".into());
        }
        let id = slot[0] as usize;
        let id = if inst.states.contains_key(&id) { id } else { next_id() };
        inst.states.insert(id, parsed.snapshot);
        inst.serialized_cache = None;
        slot[0] = id as *mut c_void;
        Ok(FMI2_OK)
    })
}

fmu_state_functions! {
    Api::Fmi2, c_char;
    fmi2_get_fmu_state "fmi2GetFMUstate", fmi2_set_fmu_state "fmi2SetFMUstate", fmi2_free_fmu_state "fmi2FreeFMUstate",
    fmi2_serialized_fmu_state_size "fmi2SerializedFMUstateSize", fmi2_serialize_fmu_state "fmi2SerializeFMUstate",
    fmi2_deserialize_fmu_state "fmi2DeSerializeFMUstate"
}

/// The `fmi3Get<Type>` and `fmi3Set<Type>` shims of the numeric types for
/// [`export_fmu!`](crate::export_fmu) (each C name with its type, C value
/// type, reader and converter of [`abi::values`](crate::abi::values)); expanded inside its module
/// `__fmi3_exports`, whose `U` is the unit type.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_get_set_shims {
    ($($get:ident $set:ident: $ty:ident $c:ty, $read:ident, $value:ident;)+) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $get(c: *mut ::std::ffi::c_void, vr: *const u32, n: usize, v: *mut $c, nv: usize) -> $crate::abi::sys3::fmi3Status {
            $crate::abi::fmi3::fmi3_get::<U, $c>(c, stringify!($get), $crate::abi::fmi3::Type3::$ty, vr, n, v, nv, $crate::abi::fmi3::$read)
        }
        #[no_mangle]
        pub unsafe extern "C" fn $set(c: *mut ::std::ffi::c_void, vr: *const u32, n: usize, v: *const $c, nv: usize) -> $crate::abi::sys3::fmi3Status {
            $crate::abi::fmi3::fmi3_set::<U, $c>(c, stringify!($set), $crate::abi::fmi3::Type3::$ty, vr, n, v, nv, $crate::abi::fmi3::$value)
        }
    )+};
}

/// The `extern "C"` FMI 2.0 and FMI 3.0 co-simulation functions of a unit
/// type (modules `__fmi2_exports` and `__fmi3_exports`), and the extra symbols
/// `fmuExportModelDescription` and `fmuExportModelDescription3` the packer
/// reads the two model descriptions from.
/// Invoke once, in the unit's FMU crate (the `cdylib` nobody links):
/// `fmu_export::export_fmu!(my_unit::MyUnit);`
#[macro_export]
macro_rules! export_fmu {
    ($ty:ty) => {
        #[doc(hidden)]
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        pub mod __fmi2_exports {
            use super::*;
            use ::std::ffi::{c_char, c_int, c_uint, c_void};
            use $crate::abi as a;
            type U = $ty;

            /// Not an FMI function: the modelDescription.xml of this unit, for the packer.
            #[no_mangle]
            pub extern "C" fn fmuExportModelDescription() -> *const c_char {
                a::exported::<U>().xml.as_ptr()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                a::TYPES_PLATFORM.as_ptr()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                a::FMI_VERSION.as_ptr()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(c: *mut c_void, on: c_int, n: usize, cats: *const *const c_char) -> c_int {
                a::fmi2_set_debug_logging::<U>(c, on, n, cats)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: *const c_char,
                ty: c_int,
                guid: *const c_char,
                res: *const c_char,
                f: *const a::fmi2CallbackFunctions,
                visible: c_int,
                logging: c_int,
            ) -> *mut c_void {
                a::fmi2_instantiate::<U>(name, ty, guid, res, f, visible, logging)
            }
            #[no_mangle]
            pub extern "C" fn fmi2FreeInstance(c: *mut c_void) {
                a::fmi2_free_instance::<U>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi2SetupExperiment(c: *mut c_void, td: c_int, tol: f64, t0: f64, sd: c_int, t1: f64) -> c_int {
                a::fmi2_setup_experiment::<U>(c, td, tol, t0, sd, t1)
            }
            #[no_mangle]
            pub extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int {
                a::fmi2_enter_initialization_mode::<U>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int {
                a::fmi2_exit_initialization_mode::<U>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int {
                a::fmi2_terminate::<U>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi2Reset(c: *mut c_void) -> c_int {
                a::fmi2_reset::<U>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const c_uint, n: usize, v: *mut f64) -> c_int {
                a::fmi2_get_real::<U>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(c: *mut c_void, vr: *const c_uint, n: usize, v: *mut c_int) -> c_int {
                a::fmi2_get_integer::<U>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(c: *mut c_void, vr: *const c_uint, n: usize, v: *mut c_int) -> c_int {
                a::fmi2_get_boolean::<U>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(c: *mut c_void, vr: *const c_uint, n: usize, v: *mut *const c_char) -> c_int {
                a::fmi2_get_string::<U>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(c: *mut c_void, vr: *const c_uint, n: usize, v: *const f64) -> c_int {
                a::fmi2_set_real::<U>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(c: *mut c_void, vr: *const c_uint, n: usize, v: *const c_int) -> c_int {
                a::fmi2_set_integer::<U>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(c: *mut c_void, vr: *const c_uint, n: usize, v: *const c_int) -> c_int {
                a::fmi2_set_boolean::<U>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(c: *mut c_void, vr: *const c_uint, n: usize, v: *const *const c_char) -> c_int {
                a::fmi2_set_string::<U>(c, vr, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, s: *mut *mut c_void) -> c_int {
                a::fmi2_get_fmu_state::<U>(c, s)
            }
            #[no_mangle]
            pub extern "C" fn fmi2SetFMUstate(c: *mut c_void, s: *mut c_void) -> c_int {
                a::fmi2_set_fmu_state::<U>(c, s)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, s: *mut *mut c_void) -> c_int {
                a::fmi2_free_fmu_state::<U>(c, s)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: *mut c_void, s: *mut c_void, size: *mut usize) -> c_int {
                a::fmi2_serialized_fmu_state_size::<U>(c, s, size)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(c: *mut c_void, s: *mut c_void, b: *mut c_char, size: usize) -> c_int {
                a::fmi2_serialize_fmu_state::<U>(c, s, b, size)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: *mut c_void, b: *const c_char, size: usize, s: *mut *mut c_void) -> c_int {
                a::fmi2_deserialize_fmu_state::<U>(c, b, size, s)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: *mut c_void,
                u: *const c_uint,
                nu: usize,
                k: *const c_uint,
                nk: usize,
                dk: *const f64,
                du: *mut f64,
            ) -> c_int {
                a::fmi2_get_directional_derivative::<U>(c, u, nu, k, nk, dk, du)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: *mut c_void, vr: *const c_uint, n: usize, o: *const c_int, v: *const f64) -> c_int {
                a::fmi2_set_real_input_derivatives::<U>(c, vr, n, o, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: *mut c_void, vr: *const c_uint, n: usize, o: *const c_int, v: *mut f64) -> c_int {
                a::fmi2_get_real_output_derivatives::<U>(c, vr, n, o, v)
            }
            #[no_mangle]
            pub extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, no_prior: c_int) -> c_int {
                a::fmi2_do_step::<U>(c, t, h, no_prior)
            }
            #[no_mangle]
            pub extern "C" fn fmi2CancelStep(c: *mut c_void) -> c_int {
                a::fmi2_cancel_step::<U>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, k: c_int, v: *mut c_int) -> c_int {
                a::fmi2_get_status::<U>(c, k, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, k: c_int, v: *mut f64) -> c_int {
                a::fmi2_get_real_status::<U>(c, k, v)
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetIntegerStatus(c: *mut c_void, k: c_int, _v: *mut c_int) -> c_int {
                a::fmi2_get_integer_status::<U>(c, k)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, k: c_int, v: *mut c_int) -> c_int {
                a::fmi2_get_boolean_status::<U>(c, k, v)
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetStringStatus(c: *mut c_void, k: c_int, _v: *mut *const c_char) -> c_int {
                a::fmi2_get_string_status::<U>(c, k)
            }

            // Each shim has the C signature the importer binds (fmi-sys typedefs).
            const _: () = {
                use a::sys as s;
                let _: s::GetTypesPlatform = fmi2GetTypesPlatform;
                let _: s::GetVersion = fmi2GetVersion;
                let _: s::SetDebugLogging = fmi2SetDebugLogging;
                let _: s::Instantiate = fmi2Instantiate;
                let _: s::FreeInstance = fmi2FreeInstance;
                let _: s::SetupExperiment = fmi2SetupExperiment;
                let _: s::ComponentFn = fmi2EnterInitializationMode;
                let _: s::ComponentFn = fmi2ExitInitializationMode;
                let _: s::ComponentFn = fmi2Terminate;
                let _: s::ComponentFn = fmi2Reset;
                let _: s::ComponentFn = fmi2CancelStep;
                let _: s::GetReal = fmi2GetReal;
                let _: s::GetInteger = fmi2GetInteger;
                let _: s::GetBoolean = fmi2GetBoolean;
                let _: s::GetString = fmi2GetString;
                let _: s::SetReal = fmi2SetReal;
                let _: s::SetInteger = fmi2SetInteger;
                let _: s::SetBoolean = fmi2SetBoolean;
                let _: s::SetString = fmi2SetString;
                let _: s::GetFMUstate = fmi2GetFMUstate;
                let _: s::SetFMUstate = fmi2SetFMUstate;
                let _: s::FreeFMUstate = fmi2FreeFMUstate;
                let _: s::SerializedFMUstateSize = fmi2SerializedFMUstateSize;
                let _: s::SerializeFMUstate = fmi2SerializeFMUstate;
                let _: s::DeSerializeFMUstate = fmi2DeSerializeFMUstate;
                let _: s::GetDirectionalDerivative = fmi2GetDirectionalDerivative;
                let _: s::RealDerivatives = fmi2SetRealInputDerivatives;
                let _: s::GetRealOutputDerivatives = fmi2GetRealOutputDerivatives;
                let _: s::DoStep = fmi2DoStep;
                let _: s::GetStatus = fmi2GetStatus;
                let _: s::GetRealStatus = fmi2GetRealStatus;
                let _: s::GetIntegerStatus = fmi2GetIntegerStatus;
                let _: s::GetBooleanStatus = fmi2GetBooleanStatus;
                let _: s::GetStringStatus = fmi2GetStringStatus;
            };
        }

        #[doc(hidden)]
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub mod __fmi3_exports {
            use super::*;
            use ::std::ffi::{c_char, c_void};
            use $crate::abi as a;
            use $crate::abi::fmi3 as f;
            use $crate::abi::fmi3::Type3 as T;
            use $crate::abi::sys3 as s;
            type U = $ty;
            type St = s::fmi3Status;
            const NO_CLOCKS: &str = "this FMU has no clocks";
            const CS_ONLY: &str = "this FMU supports co-simulation only";
            const NO_EVENT_MODE: &str = "this FMU has no event mode (hasEventMode=\"false\"); it is in step mode after fmi3ExitInitializationMode";

            /// Not an FMI function: the FMI 3.0 modelDescription.xml of this unit, for the packer.
            #[no_mangle]
            pub extern "C" fn fmuExportModelDescription3() -> *const c_char {
                a::exported::<U>().xml3.as_ptr()
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                s::VERSION.as_ptr()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(c: *mut c_void, on: bool, n: usize, cats: *const *const c_char) -> St {
                f::fmi3_set_debug_logging::<U>(c, on, n, cats)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: *const c_char,
                token: *const c_char,
                res: *const c_char,
                visible: bool,
                logging: bool,
                event_mode_used: bool,
                early_return_allowed: bool,
                _required: *const u32,
                _n_required: usize,
                env: *mut c_void,
                log: Option<s::fmi3LogMessageCallback>,
                intermediate_update: Option<s::fmi3IntermediateUpdateCallback>,
            ) -> *mut c_void {
                f::fmi3_instantiate_co_simulation::<U>(name, token, res, visible, logging, event_mode_used, early_return_allowed, env, log, intermediate_update)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: *const c_char,
                _token: *const c_char,
                _res: *const c_char,
                _visible: bool,
                _logging: bool,
                env: *mut c_void,
                log: Option<s::fmi3LogMessageCallback>,
            ) -> *mut c_void {
                f::fmi3_instantiate_other::<U>(name, env, log, "fmi3InstantiateModelExchange")
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                name: *const c_char,
                _token: *const c_char,
                _res: *const c_char,
                _visible: bool,
                _logging: bool,
                env: *mut c_void,
                log: Option<s::fmi3LogMessageCallback>,
                _clock_update: *const c_void,
                _lock_preemption: *const c_void,
                _unlock_preemption: *const c_void,
            ) -> *mut c_void {
                f::fmi3_instantiate_other::<U>(name, env, log, "fmi3InstantiateScheduledExecution")
            }
            // Model-exchange and scheduled-execution functions: present because importers bind
            // every FMI 3.0 symbol, refused because no instance of those interfaces exists.
            #[no_mangle]
            pub extern "C" fn fmi3EnterContinuousTimeMode(c: *mut c_void) -> St {
                f::fmi3_refused::<U>(c, "fmi3EnterContinuousTimeMode", CS_ONLY)
            }
            #[no_mangle]
            pub extern "C" fn fmi3CompletedIntegratorStep(c: *mut c_void, _no_prior: bool, _enter_event_mode: *mut bool, _terminate: *mut bool) -> St {
                f::fmi3_refused::<U>(c, "fmi3CompletedIntegratorStep", CS_ONLY)
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetTime(c: *mut c_void, _t: f64) -> St {
                f::fmi3_refused::<U>(c, "fmi3SetTime", CS_ONLY)
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetContinuousStates(c: *mut c_void, _x: *const f64, _n: usize) -> St {
                f::fmi3_refused::<U>(c, "fmi3SetContinuousStates", CS_ONLY)
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetContinuousStateDerivatives(c: *mut c_void, _dx: *mut f64, _n: usize) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetContinuousStateDerivatives", CS_ONLY)
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetEventIndicators(c: *mut c_void, _z: *mut f64, _n: usize) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetEventIndicators", CS_ONLY)
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetContinuousStates(c: *mut c_void, _x: *mut f64, _n: usize) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetContinuousStates", CS_ONLY)
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetNominalsOfContinuousStates(c: *mut c_void, _x: *mut f64, _n: usize) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetNominalsOfContinuousStates", CS_ONLY)
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetNumberOfEventIndicators(c: *mut c_void, _n: *mut usize) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetNumberOfEventIndicators", CS_ONLY)
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetNumberOfContinuousStates(c: *mut c_void, _n: *mut usize) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetNumberOfContinuousStates", CS_ONLY)
            }
            #[no_mangle]
            pub extern "C" fn fmi3ActivateModelPartition(c: *mut c_void, _clock: u32, _t: f64) -> St {
                f::fmi3_refused::<U>(c, "fmi3ActivateModelPartition", CS_ONLY)
            }
            #[no_mangle]
            pub extern "C" fn fmi3FreeInstance(c: *mut c_void) {
                a::fmi2_free_instance::<U>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi3EnterInitializationMode(c: *mut c_void, td: bool, tol: f64, t0: f64, sd: bool, t1: f64) -> St {
                f::fmi3_enter_initialization_mode::<U>(c, td, tol, t0, sd, t1)
            }
            #[no_mangle]
            pub extern "C" fn fmi3ExitInitializationMode(c: *mut c_void) -> St {
                f::fmi3_exit_initialization_mode::<U>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi3EnterEventMode(c: *mut c_void) -> St {
                f::fmi3_refused::<U>(c, "fmi3EnterEventMode", NO_EVENT_MODE)
            }
            #[no_mangle]
            pub extern "C" fn fmi3Terminate(c: *mut c_void) -> St {
                f::fmi3_terminate::<U>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi3Reset(c: *mut c_void) -> St {
                f::fmi3_reset::<U>(c)
            }
            $crate::__fmi3_get_set_shims! {
                fmi3GetFloat32 fmi3SetFloat32: Float32 f32, read_none, value_none;
                fmi3GetFloat64 fmi3SetFloat64: Float64 f64, read_float64, value_float64;
                fmi3GetInt8 fmi3SetInt8: Int8 i8, read_none, value_none;
                fmi3GetUInt8 fmi3SetUInt8: UInt8 u8, read_none, value_none;
                fmi3GetInt16 fmi3SetInt16: Int16 i16, read_none, value_none;
                fmi3GetUInt16 fmi3SetUInt16: UInt16 u16, read_none, value_none;
                fmi3GetInt32 fmi3SetInt32: Int32 i32, read_int32, value_int32;
                fmi3GetUInt32 fmi3SetUInt32: UInt32 u32, read_none, value_none;
                fmi3GetInt64 fmi3SetInt64: Int64 i64, read_none, value_none;
                fmi3GetUInt64 fmi3SetUInt64: UInt64 u64, read_none, value_none;
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBoolean(c: *mut c_void, vr: *const u32, n: usize, v: *mut bool, nv: usize) -> St {
                f::fmi3_get::<U, bool>(c, "fmi3GetBoolean", T::Boolean, vr, n, v, nv, f::read_boolean)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetString(c: *mut c_void, vr: *const u32, n: usize, v: *mut *const c_char, nv: usize) -> St {
                f::fmi3_get_string::<U>(c, vr, n, v, nv)
            }
            // No Binary or Clock variables: every value reference is refused before any value array is touched.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBinary(c: *mut c_void, vr: *const u32, n: usize, _sizes: *mut usize, _v: *mut *const u8, nv: usize) -> St {
                f::fmi3_get::<U, u8>(c, "fmi3GetBinary", T::Binary, vr, n, ::std::ptr::null_mut(), nv, f::read_none)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetClock(c: *mut c_void, vr: *const u32, n: usize, v: *mut bool) -> St {
                f::fmi3_get::<U, bool>(c, "fmi3GetClock", T::Clock, vr, n, v, n, f::read_none)
            }
            // C `bool` arrays are read as bytes: a byte other than 0 or 1 must not become a Rust bool.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBoolean(c: *mut c_void, vr: *const u32, n: usize, v: *const bool, nv: usize) -> St {
                f::fmi3_set::<U, u8>(c, "fmi3SetBoolean", T::Boolean, vr, n, v.cast::<u8>(), nv, f::value_boolean)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetString(c: *mut c_void, vr: *const u32, n: usize, v: *const *const c_char, nv: usize) -> St {
                f::fmi3_set::<U, *const c_char>(c, "fmi3SetString", T::String, vr, n, v, nv, f::value_string)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBinary(c: *mut c_void, vr: *const u32, n: usize, _sizes: *const usize, _v: *const *const u8, nv: usize) -> St {
                f::fmi3_set::<U, u8>(c, "fmi3SetBinary", T::Binary, vr, n, ::std::ptr::null(), nv, f::value_none)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetClock(c: *mut c_void, vr: *const u32, n: usize, v: *const bool) -> St {
                f::fmi3_set::<U, u8>(c, "fmi3SetClock", T::Clock, vr, n, v.cast::<u8>(), n, f::value_none)
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetNumberOfVariableDependencies(c: *mut c_void, _vr: u32, _n: *mut usize) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetNumberOfVariableDependencies", "this FMU does not provide per-element dependencies; see <ModelStructure>")
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetVariableDependencies(c: *mut c_void, _vr: u32, _ed: *mut usize, _i: *mut u32, _ei: *mut usize, _k: *mut s::fmi3DependencyKind, _n: usize) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetVariableDependencies", "this FMU does not provide per-element dependencies; see <ModelStructure>")
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(c: *mut c_void, st: *mut *mut c_void) -> St {
                f::fmi3_get_fmu_state::<U>(c, st)
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetFMUState(c: *mut c_void, st: *mut c_void) -> St {
                f::fmi3_set_fmu_state::<U>(c, st)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: *mut c_void, st: *mut *mut c_void) -> St {
                f::fmi3_free_fmu_state::<U>(c, st)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: *mut c_void, st: *mut c_void, size: *mut usize) -> St {
                f::fmi3_serialized_fmu_state_size::<U>(c, st, size)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializeFMUState(c: *mut c_void, st: *mut c_void, b: *mut u8, size: usize) -> St {
                f::fmi3_serialize_fmu_state::<U>(c, st, b, size)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(c: *mut c_void, b: *const u8, size: usize, st: *mut *mut c_void) -> St {
                f::fmi3_deserialize_fmu_state::<U>(c, b, size, st)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: *mut c_void,
                u: *const u32,
                nu: usize,
                k: *const u32,
                nk: usize,
                seed: *const f64,
                ns: usize,
                sens: *mut f64,
                nsens: usize,
            ) -> St {
                f::fmi3_get_directional_derivative::<U>(c, u, nu, k, nk, seed, ns, sens, nsens)
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetAdjointDerivative(
                c: *mut c_void,
                _u: *const u32,
                _nu: usize,
                _k: *const u32,
                _nk: usize,
                _seed: *const f64,
                _ns: usize,
                _sens: *mut f64,
                _nsens: usize,
            ) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetAdjointDerivative", "this FMU does not provide adjoint derivatives (providesAdjointDerivatives=\"false\")")
            }
            #[no_mangle]
            pub extern "C" fn fmi3EnterConfigurationMode(c: *mut c_void) -> St {
                f::fmi3_refused::<U>(c, "fmi3EnterConfigurationMode", "this FMU has no structural parameters")
            }
            #[no_mangle]
            pub extern "C" fn fmi3ExitConfigurationMode(c: *mut c_void) -> St {
                f::fmi3_refused::<U>(c, "fmi3ExitConfigurationMode", "this FMU has no structural parameters")
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetIntervalDecimal(c: *mut c_void, _vr: *const u32, _n: usize, _i: *mut f64, _q: *mut s::fmi3IntervalQualifier) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetIntervalDecimal", NO_CLOCKS)
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetIntervalFraction(c: *mut c_void, _vr: *const u32, _n: usize, _counters: *mut u64, _r: *mut u64, _q: *mut s::fmi3IntervalQualifier) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetIntervalFraction", NO_CLOCKS)
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetShiftDecimal(c: *mut c_void, _vr: *const u32, _n: usize, _s: *mut f64) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetShiftDecimal", NO_CLOCKS)
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetShiftFraction(c: *mut c_void, _vr: *const u32, _n: usize, _counters: *mut u64, _r: *mut u64) -> St {
                f::fmi3_refused::<U>(c, "fmi3GetShiftFraction", NO_CLOCKS)
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetIntervalDecimal(c: *mut c_void, _vr: *const u32, _n: usize, _i: *const f64) -> St {
                f::fmi3_refused::<U>(c, "fmi3SetIntervalDecimal", NO_CLOCKS)
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetIntervalFraction(c: *mut c_void, _vr: *const u32, _n: usize, _counters: *const u64, _r: *const u64) -> St {
                f::fmi3_refused::<U>(c, "fmi3SetIntervalFraction", NO_CLOCKS)
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetShiftDecimal(c: *mut c_void, _vr: *const u32, _n: usize, _s: *const f64) -> St {
                f::fmi3_refused::<U>(c, "fmi3SetShiftDecimal", NO_CLOCKS)
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetShiftFraction(c: *mut c_void, _vr: *const u32, _n: usize, _counters: *const u64, _r: *const u64) -> St {
                f::fmi3_refused::<U>(c, "fmi3SetShiftFraction", NO_CLOCKS)
            }
            #[no_mangle]
            pub extern "C" fn fmi3EvaluateDiscreteStates(c: *mut c_void) -> St {
                f::fmi3_refused::<U>(c, "fmi3EvaluateDiscreteStates", NO_EVENT_MODE)
            }
            #[no_mangle]
            pub extern "C" fn fmi3UpdateDiscreteStates(c: *mut c_void, _need_update: *mut bool, _terminate: *mut bool, _nominals_changed: *mut bool, _values_changed: *mut bool, _next_defined: *mut bool, _next: *mut f64) -> St {
                f::fmi3_refused::<U>(c, "fmi3UpdateDiscreteStates", NO_EVENT_MODE)
            }
            #[no_mangle]
            pub extern "C" fn fmi3EnterStepMode(c: *mut c_void) -> St {
                f::fmi3_refused::<U>(c, "fmi3EnterStepMode", NO_EVENT_MODE)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(c: *mut c_void, vr: *const u32, n: usize, o: *const i32, v: *mut f64, nv: usize) -> St {
                f::fmi3_get_output_derivatives::<U>(c, vr, n, o, v, nv)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(c: *mut c_void, t: f64, h: f64, no_prior: bool, ev: *mut bool, term: *mut bool, early: *mut bool, last: *mut f64) -> St {
                f::fmi3_do_step::<U>(c, t, h, no_prior, ev, term, early, last)
            }

            // Each shim has the C signature the importer binds (fmi-sys typedefs).
            const _: () = {
                let _: s::GetVersion = fmi3GetVersion;
                let _: s::SetDebugLogging = fmi3SetDebugLogging;
                let _: s::InstantiateCoSimulation = fmi3InstantiateCoSimulation;
                let _: s::InstantiateModelExchange = fmi3InstantiateModelExchange;
                let _: s::FreeInstance = fmi3FreeInstance;
                let _: s::EnterInitializationMode = fmi3EnterInitializationMode;
                let _: s::InstanceFn = fmi3ExitInitializationMode;
                let _: s::InstanceFn = fmi3EnterEventMode;
                let _: s::InstanceFn = fmi3Terminate;
                let _: s::InstanceFn = fmi3Reset;
                let _: s::InstanceFn = fmi3EnterConfigurationMode;
                let _: s::InstanceFn = fmi3ExitConfigurationMode;
                let _: s::InstanceFn = fmi3EvaluateDiscreteStates;
                let _: s::InstanceFn = fmi3EnterStepMode;
                let _: s::Get<f32> = fmi3GetFloat32;
                let _: s::Get<f64> = fmi3GetFloat64;
                let _: s::Get<i8> = fmi3GetInt8;
                let _: s::Get<u8> = fmi3GetUInt8;
                let _: s::Get<i16> = fmi3GetInt16;
                let _: s::Get<u16> = fmi3GetUInt16;
                let _: s::Get<i32> = fmi3GetInt32;
                let _: s::Get<u32> = fmi3GetUInt32;
                let _: s::Get<i64> = fmi3GetInt64;
                let _: s::Get<u64> = fmi3GetUInt64;
                let _: s::Get<s::fmi3Boolean> = fmi3GetBoolean;
                let _: s::Get<s::fmi3String> = fmi3GetString;
                let _: s::GetBinary = fmi3GetBinary;
                let _: s::GetClock = fmi3GetClock;
                let _: s::Set<f32> = fmi3SetFloat32;
                let _: s::Set<f64> = fmi3SetFloat64;
                let _: s::Set<i8> = fmi3SetInt8;
                let _: s::Set<u8> = fmi3SetUInt8;
                let _: s::Set<i16> = fmi3SetInt16;
                let _: s::Set<u16> = fmi3SetUInt16;
                let _: s::Set<i32> = fmi3SetInt32;
                let _: s::Set<u32> = fmi3SetUInt32;
                let _: s::Set<i64> = fmi3SetInt64;
                let _: s::Set<u64> = fmi3SetUInt64;
                let _: s::Set<s::fmi3Boolean> = fmi3SetBoolean;
                let _: s::Set<s::fmi3String> = fmi3SetString;
                let _: s::SetBinary = fmi3SetBinary;
                let _: s::SetClock = fmi3SetClock;
                let _: s::GetNumberOfVariableDependencies = fmi3GetNumberOfVariableDependencies;
                let _: s::GetVariableDependencies = fmi3GetVariableDependencies;
                let _: s::GetFMUState = fmi3GetFMUState;
                let _: s::SetFMUState = fmi3SetFMUState;
                let _: s::FreeFMUState = fmi3FreeFMUState;
                let _: s::SerializedFMUStateSize = fmi3SerializedFMUStateSize;
                let _: s::SerializeFMUState = fmi3SerializeFMUState;
                let _: s::DeserializeFMUState = fmi3DeserializeFMUState;
                let _: s::GetDerivative = fmi3GetDirectionalDerivative;
                let _: s::GetDerivative = fmi3GetAdjointDerivative;
                let _: s::GetIntervalDecimal = fmi3GetIntervalDecimal;
                let _: s::GetIntervalFraction = fmi3GetIntervalFraction;
                let _: s::GetShiftFraction = fmi3GetShiftFraction;
                let _: s::SetFraction = fmi3SetIntervalFraction;
                let _: s::SetFraction = fmi3SetShiftFraction;
                let _: s::UpdateDiscreteStates = fmi3UpdateDiscreteStates;
                let _: s::GetOutputDerivatives = fmi3GetOutputDerivatives;
                let _: s::DoStep = fmi3DoStep;
            };
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{declare_variables, real};

    declare_variables! {
        fn variables;
        U_IN = real("u").input().start(1.0);
        Y_END = real("y").output().no_feedthrough().describe("u at the step end, from its Taylor polynomial");
    }

    /// A unit whose output is its input at the end of the step, from the
    /// value and the derivatives the master passed ([`Store::input_at`]).
    #[derive(Clone, Serialize, Deserialize)]
    struct InputAtStepEnd;

    impl Unit for InputAtStepEnd {
        fn spec() -> ModelSpec {
            let mut spec = ModelSpec::new("input_at_step_end", "input_at_step_end", "u at the step end", variables());
            spec.capabilities.can_interpolate_inputs = true;
            spec
        }
        fn new(_: &Store, _: &mut Ctx) -> Result<Self, UnitError> {
            Ok(InputAtStepEnd)
        }
        fn compute_outputs(&mut self, _: f64, _: &mut Store, _: &mut Ctx) -> Result<(), UnitError> {
            Ok(())
        }
        fn do_step(&mut self, _: f64, h: f64, s: &mut Store, _: &mut Ctx) -> Result<StepOutcome, UnitError> {
            s.set_real(Y_END, s.input_at(U_IN, h));
            Ok(StepOutcome::Completed)
        }
    }

    /// Input derivatives apply to the one step after they were set (FMI 2.0
    /// section 4.2.1): the shell forgets them after every step, clearing the
    /// Real inputs' slots only. With u = 1, du/dt = 2 and d2u/dt2 = 4 set
    /// before a step of h = 0.5, the Taylor polynomial at the step end is
    /// 1 + 0.5 * 2 + 0.5^2 / 2 * 4 = 2.5 (hand calculation); the next step,
    /// with nothing set, sees the constant u = 1.
    /// Caught: the clearing after the step left out (the second step gave 2.5).
    #[test]
    fn input_derivatives_apply_to_one_step_only() {
        let exported = exported::<InputAtStepEnd>();
        assert_eq!(exported.real_inputs, vec![U_IN]);
        // SAFETY: valid NUL-terminated strings; no callbacks.
        let c = unsafe { fmi2_instantiate::<InputAtStepEnd>(c"one-step".as_ptr(), FMI2_COSIMULATION, exported.guid_c.as_ptr(), std::ptr::null(), std::ptr::null(), 0, 0) };
        assert!(!c.is_null());
        assert_eq!(fmi2_setup_experiment::<InputAtStepEnd>(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(fmi2_enter_initialization_mode::<InputAtStepEnd>(c), FMI2_OK);
        assert_eq!(fmi2_exit_initialization_mode::<InputAtStepEnd>(c), FMI2_OK);
        let y = || {
            let mut y = f64::NAN;
            // SAFETY: one element each.
            assert_eq!(unsafe { fmi2_get_real::<InputAtStepEnd>(c, &Y_END.0, 1, &mut y) }, FMI2_OK);
            y
        };
        let (vrs, orders, values) = ([U_IN.0, U_IN.0], [1, 2], [2.0, 4.0]);
        // SAFETY: arrays of two elements.
        assert_eq!(unsafe { fmi2_set_real_input_derivatives::<InputAtStepEnd>(c, vrs.as_ptr(), 2, orders.as_ptr(), values.as_ptr()) }, FMI2_OK);
        assert_eq!(fmi2_do_step::<InputAtStepEnd>(c, 0.0, 0.5, 1), FMI2_OK);
        assert_eq!(y(), 2.5);
        assert_eq!(fmi2_do_step::<InputAtStepEnd>(c, 0.5, 0.5, 1), FMI2_OK);
        assert_eq!(y(), 1.0, "the derivatives of the first step are forgotten");
        fmi2_free_instance::<InputAtStepEnd>(c);
    }
}
