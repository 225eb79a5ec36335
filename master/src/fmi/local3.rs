//! The in-process FMI 3.0 co-simulation backend of a [`Unit`]: one FMI 3.0
//! co-simulation instance and every `fmi3*` call the master makes on it,
//! shaped like the FMI 2.0 calls the algorithm already makes (Reals as `f64`,
//! Integers and Enumerations as `i32`, Booleans, Strings) and the FMI 3.0
//! types FMI 2.0 has not (`Int64` and `UInt32` as `i64`, `UInt64` as `u64`,
//! `Binary` as bytes; every value converted exactly and range-checked into the
//! variable's type, an out-of-range value refused naming it), so the algorithm
//! does not know which version a unit is (the `fmi3*` names in the call counts
//! tell). The same backend runs in a `cosim-host` for an isolated unit.
//!
//! Each variable's FMI 3.0 type ([`super::md::Variable::fmi3_type`]) picks the
//! typed function (`fmi3GetFloat64`, `fmi3GetFloat32`, `fmi3GetInt8`, ...,
//! `fmi3GetInt64` for an Enumeration, carried as `i32` or, with items beyond
//! `i32`, as `i64`); a batch of one type is one call, a
//! mixed batch one call per type. The calls of a list of references are made
//! once and kept (`Local3::plan`), so the lists the algorithm passes at every
//! step are grouped and laid out only at their first use.
//! An element of an array (a [`VarRef`] with an element: the array's value
//! reference and the element's offset) is read by getting its whole array and set by setting
//! its whole array from a copy kept here of the array's last values (its start
//! values at first): FMI 3.0 accesses arrays only whole (section 2.2.6.2), and
//! `fmi3Get` of an input is not allowed before initialization, when
//! parameters are set. A directional derivative of array elements is one
//! `fmi3GetDirectionalDerivative` of the whole arrays, the seed zero on the
//! elements not asked for (`WholeArrays`).
//!
//! The instance is created with `eventModeUsed` and `earlyReturnAllowed` as
//! the scenario asks ([`StepOptions`]; both `false` by default) and the
//! intermediate-update callback only for interpolated inputs (it never asks
//! the FMU to return early). `terminateSimulation` is the unit's stop request
//! (noted here, answered by [`Local3::terminate_requested`]).
//!
//! Without event mode `eventHandlingNeeded` is ignored, as the standard says
//! for `eventModeUsed = false` (FMI 3.0.2 section 4.2.4: the FMU handles its
//! events inside `fmi3DoStep`). With event mode, after
//! `fmi3ExitInitializationMode` (where the FMU is in event mode) and after
//! every `fmi3DoStep` that returns `eventHandlingNeeded = true`, the unit
//! makes the event iteration itself, inside the same [`Unit`] call:
//! `fmi3EnterEventMode` (not after initialization), `fmi3UpdateDiscreteStates`
//! until `discreteStatesNeedUpdate` is false (at most
//! [`super::me::MAX_EVENT_ITERATIONS`]), then `fmi3EnterStepMode`. Between the
//! master's calls the instance is therefore always in step mode: FMU states
//! are saved and restored only there, so a rollback never depends on whether
//! an FMU's state carries its mode. The inputs an event sees are those set
//! for the step (the units are not event-iterated together: another unit's
//! reaction reaches this one at the next step, as between FMI 2.0 units).
//! `terminateSimulation` from `fmi3UpdateDiscreteStates` is a stop request as
//! from `fmi3DoStep`; in the initial event iteration it is a failure (there
//! is no step to keep).
//!
//! Without early return an FMU that still reports `earlyReturn` fails the
//! step with a message. With it, the time the FMU stopped at
//! (`lastSuccessfulTime`) is kept for [`Unit::early_return`] (events there
//! handled as above); the master decides what to make of it
//! (`crate::algorithm`: a communication point for every unit).
//!
//! Architecture invariant: `unsafe` only in the FFI calls, each with a
//! `// SAFETY:` comment; returns statuses, never panics on what an FMU
//! returns; makes no call the FMI 3.0 state machine forbids on its own (the
//! algorithm drives the order).

use super::import::{Fmi3EventFunctions, Fmi3Functions, Fmu};
use super::instance::{checked, cosim_log_message, failed, not_loaded, CallError, FailStatus, LogMessage, LogSink};
use super::md::{StartValue, VarRef};
use super::me_model::DiscreteStates;
use super::unit::{Site, StepOptions, Unit};
use std::sync::Arc;
use fmi_schema::fmi3::VarType;
use fmi_sys::fmi3::{self, fmi3Instance, fmi3Status, FMI3_ERROR, FMI3_OK};
use std::collections::HashMap;
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_void};

/// The FMI 3.0 log callback (not variadic, unlike FMI 2.0's): hands the
/// message to the instance's [`LogSink`] like the FMI 2.0 logger does.
extern "C" fn cosim_fmi3_log(env: *mut c_void, status: fmi3Status, category: *const c_char, message: *const c_char) {
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the instance environment this master passed at
    // instantiation, a boxed `Env3` that outlives the instance.
    let sink = unsafe { &(*(env as *const Env3)).sink };
    // The FMI 3.0 status codes OK..Fatal are FMI 2.0's (0..4).
    cosim_log_message(sink as *const LogSink as *mut c_void, std::ptr::null(), status, category, message);
}

/// What the callbacks of one FMI 3.0 instance reach through its
/// `instanceEnvironment`: the log sink, and the input polynomial of the
/// current step for the intermediate-update callback.
pub(super) struct Env3 {
    pub(super) sink: LogSink,
    interpolation: std::sync::Mutex<Interpolation>,
}

/// The interpolated inputs (continuous `Float64` inputs declared
/// `intermediateUpdate="true"` of an FMU that `providesIntermediateUpdate`):
/// the FMI 3.0 counterpart of `fmi2SetRealInputDerivatives`. The master sets
/// the value at the step start and the derivatives; when the FMU asks in
/// intermediate update mode, it gets the Taylor polynomial's value at its time.
struct Interpolation {
    inst: fmi3Instance,
    set_float64: Option<fmi3::Set<f64>>,
    /// Value references, with the index of each in the vectors below.
    index: HashMap<u32, usize>,
    vrs: Vec<u32>,
    /// Value at `t0` and time derivatives of order 1..=3.
    taylor: Vec<[f64; 4]>,
    /// The step start while `fmi3DoStep` runs.
    t0: Option<f64>,
    scratch: Vec<f64>,
    moving: Vec<u32>,
}

/// `fmi3IntermediateUpdateCallback`: in intermediate update mode with
/// `intermediateVariableSetRequested`, sets the interpolated inputs to the
/// current step's polynomial at the FMU's time; never asks to return early.
/// The `fmi3Boolean` arguments are taken as bytes (nonzero = true), so an FMU
/// passing another value than 0 or 1 cannot make an invalid `bool`.
extern "C" fn cosim_fmi3_intermediate_update(
    env: *mut c_void,
    time: f64,
    set_requested: u8,
    _get_allowed: u8,
    _step_finished: u8,
    _can_return_early: u8,
    early_return_requested: *mut u8,
    _early_return_time: *mut f64,
) {
    if !early_return_requested.is_null() {
        // SAFETY: the FMU passes a pointer to its `fmi3Boolean` (one byte).
        unsafe { *early_return_requested = 0 };
    }
    if env.is_null() || set_requested == 0 {
        return;
    }
    // SAFETY: as in `cosim_fmi3_log`.
    let env = unsafe { &*(env as *const Env3) };
    let Ok(mut guard) = env.interpolation.lock() else { return };
    let ip = &mut *guard;
    let (Some(t0), Some(set)) = (ip.t0, ip.set_float64) else { return };
    if ip.vrs.is_empty() {
        return;
    }
    // Only inputs with derivatives this step: the others keep the value the FMU has.
    let s = time - t0;
    ip.scratch.clear();
    ip.moving.clear();
    for (c, &vr) in ip.taylor.iter().zip(&ip.vrs) {
        if c[1..].iter().any(|&d| d != 0.0) {
            ip.moving.push(vr);
            ip.scratch.push(c[0] + s * (c[1] + s * (c[2] / 2.0 + s * c[3] / 6.0)));
        }
    }
    if ip.moving.is_empty() {
        return;
    }
    // SAFETY: the live instance that called us, in intermediate update mode,
    // where setting inputs declared `intermediateUpdate` is allowed (FMI 3.0
    // section 4.2.2); `moving` and `scratch` have the same length (scalars).
    let status = unsafe { set(ip.inst, ip.moving.as_ptr(), ip.moving.len(), ip.scratch.as_ptr(), ip.scratch.len()) };
    if status > fmi3::FMI3_WARNING {
        if let Ok(mut r) = env.sink.recent.lock() {
            r.push(LogMessage {
                status: "Error".into(),
                category: "cosim".into(),
                message: format!("fmi3SetFloat64 of the interpolated inputs at t = {time} s (intermediate update) returned status {status}"),
            });
        }
    }
}

/// One FMI 3.0 instance in this process.
pub(super) struct Local3 {
    pub(super) inst: fmi3Instance,
    fns: Fmi3Functions,
    pub(super) env: Box<Env3>,
    states: Vec<fmi3::fmi3FMUState>,
    /// Per state slot: the interpolated inputs' values when it was saved.
    saved_inputs: Vec<Vec<f64>>,
    /// Whether the FMU has interpolated inputs (so that a set of other inputs
    /// never takes the interpolation's lock).
    interpolates: bool,
    /// The value reference's FMI 3.0 type, for every variable in the master's view.
    types: HashMap<u32, VarType>,
    /// The number of elements of every array of the view, by the array's value reference.
    array_len: HashMap<u32, u32>,
    /// The calls of the lists of references got or set so far ([`Local3::plan`]).
    plans: Vec<Arc<CallPlan>>,
    /// Which kept plan a new list replaces once [`MAX_PLANS`] are kept.
    next_plan: usize,
    /// The last values set (at first the start values) of every array with
    /// elements the master may set, by the array's value reference.
    set_arrays: HashMap<u32, Vec<u64>>,
    /// The last `fmi3DoStep` (or its event iteration) set `terminateSimulation`.
    terminate: bool,
    /// `eventModeUsed` and `earlyReturnAllowed` as instantiated.
    options: StepOptions,
    /// The event-mode functions (bound when `options.event_mode`).
    events: Option<Fmi3EventFunctions>,
    /// The last `fmi3DoStep` returned `eventHandlingNeeded` at this time (event mode only).
    event_at: Option<f64>,
    /// The last `fmi3DoStep` returned early at this time (early return only).
    early: Option<f64>,
    /// Tolerance, start and stop time for `fmi3EnterInitializationMode` (FMI 3.0
    /// has no `fmi2SetupExperiment`: [`Unit::setup_experiment`] keeps them here).
    experiment: (Option<f64>, f64, Option<f64>),
    /// The FMU (its library stays loaded while the instance lives).
    fmu: Arc<Fmu>,
}

// SAFETY: FMI 3.0 allows an instance to be called from any thread as long as
// calls to one instance are not concurrent; every call takes `&mut self`.
unsafe impl Send for Local3 {}

/// How many lists of references a unit keeps the calls of ([`Local3::plan`]):
/// the algorithm's few hot lists (a unit's outputs by type, its inputs), with
/// room for one-off lists (parameter settings) that replace each other.
const MAX_PLANS: usize = 64;

/// The calls that get or set one list of references: one [`TypedCall`] per
/// FMI 3.0 type among them, in first-seen order.
struct CallPlan {
    /// The list.
    refs: Vec<VarRef>,
    /// Its calls.
    groups: Vec<TypedCall>,
}

/// One typed `fmi3Get*`/`fmi3Set*` call of a list: the list's indices of its
/// type `ty`, the FMU's value references the call names (an array once for
/// all its elements there), the number of values they hold and where each
/// asked value is among them ([`layout`]).
struct TypedCall {
    ty: VarType,
    idx: Vec<usize>,
    sub: Vec<u32>,
    n: usize,
    at: Vec<usize>,
}

/// The worse of two statuses (FMI 3.0 orders them OK < Warning < Discard < Error < Fatal).
fn worst(a: fmi3Status, b: fmi3Status) -> fmi3Status {
    a.max(b)
}

impl Local3 {
    /// `fmi3InstantiateCoSimulation`, or with `model_exchange`
    /// `fmi3InstantiateModelExchange` (the FMU under the model-exchange adapter,
    /// [`super::me3`]; no interpolated inputs); on failure, what the FMU logged.
    pub(super) fn instantiate(fmu: &Arc<Fmu>, name: &str, sink: LogSink, model_exchange: bool) -> Result<Local3, Vec<String>> {
        Local3::instantiate_with(fmu, name, sink, model_exchange, StepOptions::default())
    }

    /// As [`Local3::instantiate`], a co-simulation instance with `options`
    /// (`eventModeUsed`, `earlyReturnAllowed`; a model-exchange instance has neither).
    pub(super) fn instantiate_with(fmu: &Arc<Fmu>, name: &str, sink: LogSink, model_exchange: bool, options: StepOptions) -> Result<Local3, Vec<String>> {
        let Some(fns) = fmu.fns3().copied() else {
            return Err(vec![not_loaded(fmu, "3.0")]);
        };
        if model_exchange && options != StepOptions::default() {
            return Err(vec![format!("{}: event_mode and early_return are options of FMI 3.0 co-simulation, not of model exchange", fmu.label())]);
        }
        if options.event_mode && fns.event_mode.is_none() {
            return Err(vec![format!(
                "{} does not export fmi3EnterEventMode, fmi3UpdateDiscreteStates and fmi3EnterStepMode, which event_mode = true needs",
                fmu.label()
            )]);
        }
        let (cs, me) = (fns.instantiate, fns.me.map(|m| m.instantiate));
        let missing = if model_exchange { me.is_none() } else { cs.is_none() };
        if missing {
            let kind = if model_exchange { "<ModelExchange>" } else { "<CoSimulation>" };
            return Err(vec![format!("{} has no {kind} interface", fmu.label())]);
        }
        let cname = CString::new(name).map_err(|_| vec!["instance name contains NUL".to_string()])?;
        let token = CString::new(fmu.md.guid.as_str()).map_err(|_| vec!["instantiationToken contains NUL".to_string()])?;
        let res = CString::new(fmu.resource_path()).map_err(|_| vec!["path contains NUL".to_string()])?;
        let vrs = if model_exchange { Vec::new() } else { fmu.interpolated_inputs() };
        let interpolates = !vrs.is_empty();
        let env = Box::new(Env3 {
            sink,
            interpolation: std::sync::Mutex::new(Interpolation {
                inst: std::ptr::null_mut(),
                set_float64: Some(fns.set_float64),
                index: vrs.iter().enumerate().map(|(i, &vr)| (vr, i)).collect(),
                taylor: vec![[0.0; 4]; vrs.len()],
                vrs,
                t0: None,
                scratch: Vec::new(),
                moving: Vec::new(),
            }),
        });
        // SAFETY: the callback takes its `fmi3Boolean` arguments as bytes: C
        // `bool` and `uint8_t` are passed alike (one byte, zero-extended) in the
        // C calling conventions of the platforms this master runs on.
        let intermediate: fmi3::fmi3IntermediateUpdateCallback = unsafe {
            std::mem::transmute::<
                extern "C" fn(*mut c_void, f64, u8, u8, u8, u8, *mut u8, *mut f64),
                fmi3::fmi3IntermediateUpdateCallback,
            >(cosim_fmi3_intermediate_update)
        };
        let has_interpolation = !model_exchange && fmu.md.co_simulation.can_interpolate_inputs;
        let env_ptr = &*env as *const Env3 as *mut c_void;
        let inst = match (model_exchange, me, cs) {
            // SAFETY: all strings are NUL-terminated and outlive the call; the
            // environment pointer is the boxed `Env3`, owned by the returned Local3 and
            // so alive until after fmi3FreeInstance (FMI 3.0 sec. 2.3.1).
            (true, Some(me), _) => unsafe { me(cname.as_ptr(), token.as_ptr(), res.as_ptr(), false, true, env_ptr, Some(cosim_fmi3_log)) },
            // SAFETY: as for model exchange; eventModeUsed and earlyReturnAllowed
            // as asked; no intermediate variables (null, 0);
            // the intermediate-update callback only for an FMU that provides
            // intermediate update.
            (false, _, Some(cs)) => unsafe {
                cs(
                    cname.as_ptr(),
                    token.as_ptr(),
                    res.as_ptr(),
                    false,
                    true,
                    options.event_mode,
                    options.early_return,
                    std::ptr::null(),
                    0,
                    env_ptr,
                    Some(cosim_fmi3_log),
                    has_interpolation.then_some(intermediate),
                )
            },
            _ => std::ptr::null_mut(),
        };
        if inst.is_null() {
            let mut msgs: Vec<String> =
                env.sink.recent.lock().map(|m| m.iter().map(|m| m.message.clone()).collect()).unwrap_or_default();
            let call = if model_exchange { "fmi3InstantiateModelExchange" } else { "fmi3InstantiateCoSimulation" };
            msgs.insert(0, format!("{call} returned NULL"));
            return Err(msgs);
        }
        if let Ok(mut ip) = env.interpolation.lock() {
            ip.inst = inst;
        }
        let types = fmu.md.variables.iter().filter_map(|v| Some((v.vr, v.fmi3_type?))).collect();
        let array_len: HashMap<u32, u32> = fmu.md.variables.iter().filter_map(|v| Some((v.vr, v.element?.len))).collect();
        let mut set_arrays: HashMap<u32, Vec<u64>> = HashMap::new();
        for v in &fmu.md.variables {
            let Some(e) = v.element else { continue };
            if !matches!(v.causality, super::md::Causality::Parameter | super::md::Causality::Input) {
                continue;
            }
            // In the bits of the carrier the element is set with.
            let start = match &v.start {
                Some(StartValue::Real(x)) => x.to_bits(),
                Some(StartValue::Integer(x)) => x.to_bits64(),
                Some(StartValue::Int64(x)) => x.to_bits64(),
                Some(StartValue::UInt64(x)) => *x,
                Some(StartValue::Boolean(b)) => b.to_bits64(),
                _ => 0,
            };
            set_arrays.entry(v.vr).or_insert_with(|| vec![0; e.len as usize])[e.offset as usize] = start;
        }
        Ok(Local3 {
            inst,
            fns,
            env,
            states: Vec::new(),
            saved_inputs: Vec::new(),
            interpolates,
            types,
            array_len,
            plans: Vec::new(),
            next_plan: 0,
            set_arrays,
            terminate: false,
            options,
            events: if options.event_mode { fns.event_mode } else { None },
            event_at: None,
            early: None,
            experiment: (None, 0.0, None),
            fmu: fmu.clone(),
        })
    }

    /// Note a message of the master's own in the sink (read by the failed call's error).
    fn note(&self, message: String) {
        if let Ok(mut r) = self.env.sink.recent.lock() {
            r.push(LogMessage {
                status: "Error".into(),
                category: "cosim".into(),
                message,
            });
        }
    }

    /// The FMI 3.0 type of `r` (an element's is its array's), or an error status with a message.
    fn type_of(&self, r: VarRef) -> Result<VarType, fmi3Status> {
        self.types.get(&r.vr).copied().ok_or_else(|| {
            self.note(format!("{r} is no variable this master imports"));
            FMI3_ERROR
        })
    }

    /// The FMU's value references of `refs`, all scalars (the types that have
    /// no arrays in the master's view: String, Binary), or an error status naming an element.
    fn scalar_vrs(&self, refs: &[VarRef]) -> Result<Vec<u32>, fmi3Status> {
        refs.iter()
            .map(|r| match r.element {
                None => Ok(r.vr),
                Some(_) => {
                    self.note(format!("{r} is an array element of a type the master accesses only as scalars"));
                    Err(FMI3_ERROR)
                }
            })
            .collect()
    }

    /// The calls for the list `vrs` ([`CallPlan`]): made once per list and
    /// kept (up to [`MAX_PLANS`] lists, the oldest replaced), so that a list
    /// the algorithm passes at every step is grouped and laid out once. A
    /// reference of no imported variable or one that fits no array is an error
    /// status with a message.
    fn plan(&mut self, vrs: &[VarRef]) -> Result<Arc<CallPlan>, fmi3Status> {
        if let Some(p) = self.plans.iter().find(|p| p.refs == vrs) {
            return Ok(p.clone());
        }
        let mut groups: Vec<TypedCall> = Vec::new();
        for (i, &r) in vrs.iter().enumerate() {
            let ty = self.type_of(r)?;
            match groups.iter_mut().find(|g| g.ty == ty) {
                Some(g) => g.idx.push(i),
                None => groups.push(TypedCall { ty, idx: vec![i], sub: Vec::new(), n: 0, at: Vec::new() }),
            }
        }
        for g in &mut groups {
            let (sub, n, at) = layout(&self.array_len, vrs, &g.idx).map_err(|why| {
                self.note(why);
                FMI3_ERROR
            })?;
            (g.sub, g.n, g.at) = (sub, n, at);
        }
        let plan = Arc::new(CallPlan { refs: vrs.to_vec(), groups });
        if self.plans.len() < MAX_PLANS {
            self.plans.push(plan.clone());
        } else {
            self.plans[self.next_plan % MAX_PLANS] = plan.clone();
            self.next_plan = self.next_plan.wrapping_add(1);
        }
        Ok(plan)
    }

    /// `fmi3Get<T>` of the variables `tc.idx` of `vrs`, converted into `out[idx]`.
    fn get_typed<T: Copy + Default, U>(
        &self,
        f: fmi3::Get<T>,
        vrs: &[VarRef],
        tc: &TypedCall,
        out: &mut [U],
        conv: impl Fn(T) -> Option<U>,
    ) -> fmi3Status {
        let (sub, n, at, idx) = (&tc.sub, tc.n, &tc.at, &tc.idx);
        let mut vals = vec![T::default(); n];
        // SAFETY: live instance; `sub` lists value references whose values
        // (scalars one each, arrays their length) are `n` in all, the length of `vals`.
        let s = unsafe { f(self.inst, sub.as_ptr(), sub.len(), vals.as_mut_ptr(), vals.len()) };
        if s > fmi3::FMI3_WARNING {
            return s;
        }
        for (&i, &k) in idx.iter().zip(at) {
            match conv(vals[k]) {
                Some(u) => out[i] = u,
                None => {
                    self.note(format!("value of {} does not fit the master's 32-bit integer", vrs[i]));
                    // (Only an Enumeration item beyond i32 gets here: every other type's values fit its carrier.)
                    return FMI3_ERROR;
                }
            }
        }
        s
    }

    /// `fmi3Set<T>` of the variables `tc.idx` of `vrs` to `values[idx]`, converted;
    /// an array element sets its whole array (the others at their last values).
    fn set_typed<T: Copy, U: Copy + Bits>(
        &mut self,
        f: fmi3::Set<T>,
        vrs: &[VarRef],
        tc: &TypedCall,
        values: &[U],
        conv: impl Fn(U) -> Option<T>,
    ) -> fmi3Status {
        let (sub, at, idx) = (&tc.sub, &tc.at, &tc.idx);
        let mut flat: Vec<Option<U>> = Vec::with_capacity(at.len());
        for &vr in sub {
            match self.set_arrays.get(&vr) {
                Some(last) => flat.extend(last.iter().map(|&x| Some(U::from_bits64(x)))),
                None if self.array_len.contains_key(&vr) => {
                    self.note(format!("value reference {vr} is an array that is neither a parameter nor an input"));
                    return FMI3_ERROR;
                }
                None => flat.push(None),
            }
        }
        for (&i, &k) in idx.iter().zip(at) {
            flat[k] = Some(values[i]);
        }
        let mut vals = Vec::with_capacity(flat.len());
        for (k, v) in flat.iter().enumerate() {
            let Some(t) = v.and_then(&conv) else {
                let i = at.iter().position(|&a| a == k).map_or(vrs[tc.idx[0]], |j| vrs[idx[j]]);
                self.note(format!("value for {i} is out of the variable type's range"));
                return FMI3_ERROR;
            };
            vals.push(t);
        }
        // SAFETY: live instance; `sub` lists value references whose values
        // (scalars one each, arrays their length) are `vals.len()` in all.
        let s = unsafe { f(self.inst, sub.as_ptr(), sub.len(), vals.as_ptr(), vals.len()) };
        if s <= fmi3::FMI3_WARNING {
            for &i in idx.iter() {
                if let Some(k) = vrs[i].element {
                    if let Some(last) = self.set_arrays.get_mut(&vrs[i].vr) {
                        last[k as usize] = values[i].to_bits64();
                    }
                }
            }
        }
        s
    }

    /// `fmi3EnterInitializationMode` with the tolerance, start and stop time of [`Local3::experiment`].
    fn c_enter_initialization_mode(&mut self) -> fmi3Status {
        let (tolerance, start, stop) = self.experiment;
        // SAFETY: live instance; plain values.
        unsafe {
            (self.fns.enter_initialization_mode)(
                self.inst,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        }
    }

    /// `fmi3ExitInitializationMode`.
    fn c_exit_initialization_mode(&mut self) -> fmi3Status {
        // SAFETY: live instance.
        unsafe { (self.fns.exit_initialization_mode)(self.inst) }
    }

    /// `fmi3Terminate`.
    fn c_terminate(&mut self) -> fmi3Status {
        // SAFETY: live instance.
        unsafe { (self.fns.terminate)(self.inst) }
    }

    /// Reals: `fmi3GetFloat64` / `fmi3GetFloat32`.
    fn c_get_real(&mut self, vrs: &[VarRef], out: &mut [f64]) -> fmi3Status {
        let f = self.fns;
        let plan = match self.plan(vrs) {
            Ok(p) => p,
            Err(s) => return s,
        };
        let mut s = FMI3_OK;
        for tc in &plan.groups {
            let t = tc.ty;
            s = worst(
                s,
                match t {
                    VarType::Float64 => self.get_typed(f.get_float64, vrs, tc, out, Some),
                    VarType::Float32 => self.get_typed(f.get_float32, vrs, tc, out, |x| Some(f64::from(x))),
                    _ => self.wrong_type(vrs[tc.idx[0]], t, "Real"),
                },
            );
            if s > fmi3::FMI3_WARNING {
                return s;
            }
        }
        s
    }

    fn wrong_type(&self, r: VarRef, t: VarType, asked: &str) -> fmi3Status {
        self.note(format!("{r} is {t:?}, not accessed as {asked}"));
        FMI3_ERROR
    }

    /// Every reference of `vrs` is a variable of type `ty` (asked for as
    /// `asked`, the FMI 2.0-shaped call's type), or the error status with a
    /// message naming the first that is not.
    fn all_of(&self, vrs: &[VarRef], ty: VarType, asked: &str) -> Result<(), fmi3Status> {
        match vrs.iter().find(|r| self.types.get(&r.vr) != Some(&ty)) {
            None => Ok(()),
            Some(&r) => Err(match self.types.get(&r.vr) {
                Some(&t) => self.wrong_type(r, t, asked),
                None => {
                    self.note(format!("{r} is no variable of this FMU, not accessed as {asked}"));
                    FMI3_ERROR
                }
            }),
        }
    }

    /// Integers and Enumerations: `fmi3GetInt8` .. `fmi3GetInt32`, `fmi3GetInt64` (Enumerations).
    fn c_get_integer(&mut self, vrs: &[VarRef], out: &mut [i32]) -> fmi3Status {
        let f = self.fns;
        let plan = match self.plan(vrs) {
            Ok(p) => p,
            Err(s) => return s,
        };
        let mut s = FMI3_OK;
        for tc in &plan.groups {
            let t = tc.ty;
            s = worst(
                s,
                match t {
                    VarType::Int32 => self.get_typed(f.get_int32, vrs, tc, out, Some),
                    VarType::Int8 => self.get_typed(f.get_int8, vrs, tc, out, |x| Some(i32::from(x))),
                    VarType::UInt8 => self.get_typed(f.get_uint8, vrs, tc, out, |x| Some(i32::from(x))),
                    VarType::Int16 => self.get_typed(f.get_int16, vrs, tc, out, |x| Some(i32::from(x))),
                    VarType::UInt16 => self.get_typed(f.get_uint16, vrs, tc, out, |x| Some(i32::from(x))),
                    VarType::Enumeration => self.get_typed(f.get_int64, vrs, tc, out, |x| i32::try_from(x).ok()),
                    _ => self.wrong_type(vrs[tc.idx[0]], t, "Integer"),
                },
            );
            if s > fmi3::FMI3_WARNING {
                return s;
            }
        }
        s
    }

    /// `fmi3GetBoolean` (read as bytes: nonzero is `true`).
    fn c_get_boolean(&mut self, vrs: &[VarRef], out: &mut [bool]) -> fmi3Status {
        let plan = match self.all_of(vrs, VarType::Boolean, "Boolean").and_then(|()| self.plan(vrs)) {
            Ok(p) => p,
            Err(s) => return s,
        };
        match plan.groups.first() {
            Some(tc) => self.get_typed(self.fns.get_boolean, vrs, tc, out, |b: u8| Some(b != 0)),
            None => FMI3_OK,
        }
    }

    /// `fmi3GetString`, copied out at once (valid only until the FMU's next call); NULL is empty.
    fn c_get_string(&mut self, vrs: &[VarRef], out: &mut [String]) -> fmi3Status {
        if let Err(s) = self.all_of(vrs, VarType::String, "String") {
            return s;
        }
        let vrs = match self.scalar_vrs(vrs) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let mut ptrs: Vec<fmi3::fmi3String> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: live instance; `vrs` and `ptrs` have `vrs.len()` elements (scalars).
        let s = unsafe { (self.fns.get_string)(self.inst, vrs.as_ptr(), vrs.len(), ptrs.as_mut_ptr(), ptrs.len()) };
        if s <= fmi3::FMI3_WARNING {
            for (o, &p) in out.iter_mut().zip(&ptrs) {
                o.clear();
                if !p.is_null() {
                    // SAFETY: the FMU returned NUL-terminated strings, valid until its next call.
                    o.push_str(&unsafe { CStr::from_ptr(p) }.to_string_lossy());
                }
            }
        }
        s
    }

    /// `Int64`, `UInt32` and an Enumeration with items beyond `i32` as `i64`:
    /// `fmi3GetInt64` / `fmi3GetUInt32`.
    fn c_get_int64(&mut self, vrs: &[VarRef], out: &mut [i64]) -> fmi3Status {
        let f = self.fns;
        self.per_type(vrs, "Int64", |l, t, tc| match t {
            VarType::Int64 | VarType::Enumeration => Some(l.get_typed(f.get_int64, vrs, tc, out, Some)),
            VarType::UInt32 => Some(l.get_typed(f.get_uint32, vrs, tc, out, |x| Some(i64::from(x)))),
            _ => None,
        })
    }

    /// `fmi3GetUInt64`.
    fn c_get_uint64(&mut self, vrs: &[VarRef], out: &mut [u64]) -> fmi3Status {
        let f = self.fns;
        self.per_type(vrs, "UInt64", |l, t, tc| (t == VarType::UInt64).then(|| l.get_typed(f.get_uint64, vrs, tc, out, Some)))
    }

    /// `fmi3SetInt64` (`Int64`, Enumerations) / `fmi3SetUInt32` (a value
    /// outside `0..=u32::MAX` is refused).
    fn c_set_int64(&mut self, vrs: &[VarRef], values: &[i64]) -> fmi3Status {
        let f = self.fns;
        self.per_type(vrs, "Int64", |l, t, tc| match t {
            VarType::Int64 | VarType::Enumeration => Some(l.set_typed(f.set_int64, vrs, tc, values, Some)),
            VarType::UInt32 => Some(l.set_typed(f.set_uint32, vrs, tc, values, |x| u32::try_from(x).ok())),
            _ => None,
        })
    }

    /// `fmi3SetUInt64`.
    fn c_set_uint64(&mut self, vrs: &[VarRef], values: &[u64]) -> fmi3Status {
        let f = self.fns;
        self.per_type(vrs, "UInt64", |l, t, tc| (t == VarType::UInt64).then(|| l.set_typed(f.set_uint64, vrs, tc, values, Some)))
    }

    /// One typed call per FMI 3.0 type among `vrs` (`call` answers `None` for
    /// a type that is not accessed as `asked`); the worst status, stopping at the first error.
    fn per_type(
        &mut self,
        vrs: &[VarRef],
        asked: &str,
        mut call: impl FnMut(&mut Local3, VarType, &TypedCall) -> Option<fmi3Status>,
    ) -> fmi3Status {
        let plan = match self.plan(vrs) {
            Ok(p) => p,
            Err(s) => return s,
        };
        let mut s = FMI3_OK;
        for tc in &plan.groups {
            let t = tc.ty;
            let st = match call(self, t, tc) {
                Some(st) => st,
                None => self.wrong_type(vrs[tc.idx[0]], t, asked),
            };
            s = worst(s, st);
            if s > fmi3::FMI3_WARNING {
                return s;
            }
        }
        s
    }

    /// `fmi3GetBinary` of scalars (Binary arrays are refused at load), the
    /// bytes copied out at once (valid only until the FMU's next call).
    fn c_get_binary(&mut self, vrs: &[VarRef], out: &mut [Vec<u8>]) -> fmi3Status {
        if let Err(s) = self.all_of(vrs, VarType::Binary, "Binary") {
            return s;
        }
        let vrs = match self.scalar_vrs(vrs) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let mut sizes = vec![0usize; vrs.len()];
        let mut ptrs: Vec<fmi3::fmi3Binary> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: live instance; `vrs`, `sizes` and `ptrs` have `vrs.len()` elements (scalars).
        let s = unsafe { (self.fns.get_binary)(self.inst, vrs.as_ptr(), vrs.len(), sizes.as_mut_ptr(), ptrs.as_mut_ptr(), ptrs.len()) };
        if s <= fmi3::FMI3_WARNING {
            for ((o, &p), &n) in out.iter_mut().zip(&ptrs).zip(&sizes) {
                o.clear();
                if !p.is_null() && n > 0 {
                    // SAFETY: the FMU returned `n` bytes at `p`, valid until its next call.
                    o.extend_from_slice(unsafe { std::slice::from_raw_parts(p, n) });
                }
            }
        }
        s
    }

    /// `fmi3SetBinary` of scalars.
    fn c_set_binary(&mut self, vrs: &[VarRef], values: &[&[u8]]) -> fmi3Status {
        if let Err(s) = self.all_of(vrs, VarType::Binary, "Binary") {
            return s;
        }
        let vrs = match self.scalar_vrs(vrs) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let sizes: Vec<usize> = values.iter().map(|b| b.len()).collect();
        let ptrs: Vec<fmi3::fmi3Binary> = values.iter().map(|b| b.as_ptr()).collect();
        // SAFETY: live instance; `vrs`, `sizes` and `ptrs` have `vrs.len()`
        // elements; each pointer has its size in bytes and outlives the call (the FMU copies them).
        unsafe { (self.fns.set_binary)(self.inst, vrs.as_ptr(), vrs.len(), sizes.as_ptr(), ptrs.as_ptr(), ptrs.len()) }
    }

    /// The values at the step start of the interpolated inputs among `vrs`.
    fn note_interpolated_values(&mut self, vrs: &[VarRef], values: &[f64]) {
        if !self.interpolates {
            return;
        }
        let Ok(mut ip) = self.env.interpolation.lock() else { return };
        for (r, &x) in vrs.iter().zip(values) {
            if let (Some(&i), None) = (ip.index.get(&r.vr), r.element) {
                ip.taylor[i][0] = x;
            }
        }
    }

    /// The derivatives of the interpolated inputs for the next step (the
    /// meaning of `fmi2SetRealInputDerivatives`: order 1..=3 of each input);
    /// an input that is not interpolated is refused.
    fn c_set_real_input_derivatives(&mut self, vrs: &[VarRef], orders: &[i32], values: &[f64]) -> fmi3Status {
        let Ok(mut ip) = self.env.interpolation.lock() else { return FMI3_ERROR };
        for ((r, &k), &x) in vrs.iter().zip(orders).zip(values) {
            let (Some(&i), None, 1..=3) = (ip.index.get(&r.vr), r.element, k) else {
                drop(ip);
                self.note(format!(
                    "{r}: no derivative of order {k} (interpolated are the continuous Float64 inputs with intermediateUpdate=\"true\", orders 1 to 3)"
                ));
                return FMI3_ERROR;
            };
            ip.taylor[i][k as usize] = x;
        }
        FMI3_OK
    }

    /// Reals: `fmi3SetFloat64` / `fmi3SetFloat32`.
    fn c_set_real(&mut self, vrs: &[VarRef], values: &[f64]) -> fmi3Status {
        self.note_interpolated_values(vrs, values);
        let f = self.fns;
        let plan = match self.plan(vrs) {
            Ok(p) => p,
            Err(s) => return s,
        };
        let mut s = FMI3_OK;
        for tc in &plan.groups {
            let t = tc.ty;
            s = worst(
                s,
                match t {
                    VarType::Float64 => self.set_typed(f.set_float64, vrs, tc, values, Some),
                    VarType::Float32 => self.set_typed(f.set_float32, vrs, tc, values, |x| Some(x as f32)),
                    _ => self.wrong_type(vrs[tc.idx[0]], t, "Real"),
                },
            );
            if s > fmi3::FMI3_WARNING {
                return s;
            }
        }
        s
    }

    /// Integers and Enumerations, range-checked into the variable's type.
    fn c_set_integer(&mut self, vrs: &[VarRef], values: &[i32]) -> fmi3Status {
        let f = self.fns;
        let plan = match self.plan(vrs) {
            Ok(p) => p,
            Err(s) => return s,
        };
        let mut s = FMI3_OK;
        for tc in &plan.groups {
            let t = tc.ty;
            s = worst(
                s,
                match t {
                    VarType::Int32 => self.set_typed(f.set_int32, vrs, tc, values, Some),
                    VarType::Int8 => self.set_typed(f.set_int8, vrs, tc, values, |x| i8::try_from(x).ok()),
                    VarType::UInt8 => self.set_typed(f.set_uint8, vrs, tc, values, |x| u8::try_from(x).ok()),
                    VarType::Int16 => self.set_typed(f.set_int16, vrs, tc, values, |x| i16::try_from(x).ok()),
                    VarType::UInt16 => self.set_typed(f.set_uint16, vrs, tc, values, |x| u16::try_from(x).ok()),
                    VarType::Enumeration => self.set_typed(f.set_int64, vrs, tc, values, |x| Some(i64::from(x))),
                    _ => self.wrong_type(vrs[tc.idx[0]], t, "Integer"),
                },
            );
            if s > fmi3::FMI3_WARNING {
                return s;
            }
        }
        s
    }

    /// `fmi3SetBoolean`.
    fn c_set_boolean(&mut self, vrs: &[VarRef], values: &[bool]) -> fmi3Status {
        let plan = match self.all_of(vrs, VarType::Boolean, "Boolean").and_then(|()| self.plan(vrs)) {
            Ok(p) => p,
            Err(s) => return s,
        };
        match plan.groups.first() {
            Some(tc) => self.set_typed(self.fns.set_boolean, vrs, tc, values, Some),
            None => FMI3_OK,
        }
    }

    /// `fmi3SetString` (NUL characters removed).
    fn c_set_string(&mut self, vrs: &[VarRef], values: &[&str]) -> fmi3Status {
        if let Err(s) = self.all_of(vrs, VarType::String, "String") {
            return s;
        }
        let vrs = match self.scalar_vrs(vrs) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let owned: Vec<CString> = values.iter().map(|s| CString::new(s.replace('\0', "")).unwrap_or_default()).collect();
        let ptrs: Vec<fmi3::fmi3String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: live instance; the C strings outlive the call (the FMU copies them).
        unsafe { (self.fns.set_string)(self.inst, vrs.as_ptr(), vrs.len(), ptrs.as_ptr(), ptrs.len()) }
    }

    /// `fmi3GetDirectionalDerivative`: `out = J[unknowns, knowns] * seed`, for
    /// scalars and array elements alike ([`WholeArrays`]: the FMU is asked
    /// for whole arrays, the seed 0 on the elements not asked for, and the
    /// elements asked for are picked out of its sensitivities).
    fn c_directional_derivative(&mut self, unknowns: &[VarRef], knowns: &[VarRef], seed: &[f64], out: &mut [f64]) -> fmi3Status {
        let Some(f) = self.fns.get_directional_derivative else {
            self.note("fmi3GetDirectionalDerivative is not exported".into());
            return FMI3_ERROR;
        };
        let whole = match WholeArrays::of(&self.array_len, unknowns, knowns, seed) {
            Ok(w) => w,
            Err(why) => {
                self.note(why);
                return FMI3_ERROR;
            }
        };
        let mut sensitivity = vec![0.0; whole.sensitivities];
        // SAFETY: live instance; `whole.unknowns` and `whole.knowns` are the
        // FMU's value references, and `whole.seed` and `sensitivity` have the
        // numbers of values they hold (a scalar one, an array its length), the
        // serialization FMI 3.0.2 section 2.2.11 asks for.
        let s = unsafe {
            f(
                self.inst,
                whole.unknowns.as_ptr(),
                whole.unknowns.len(),
                whole.knowns.as_ptr(),
                whole.knowns.len(),
                whole.seed.as_ptr(),
                whole.seed.len(),
                sensitivity.as_mut_ptr(),
                sensitivity.len(),
            )
        };
        if s <= fmi3::FMI3_WARNING {
            whole.pick(&sensitivity, out);
        }
        s
    }

    /// `fmi3DoStep(t, h, noSetFMUStatePriorToCurrentPoint = false)`. A set
    /// `terminateSimulation` is noted for [`Local3::terminate_requested`] and
    /// the step returns `fmi3Discard`, as an FMI 2.0 unit's stop request does;
    /// with event mode an `eventHandlingNeeded` is noted in `event_at` (the
    /// event iteration follows in [`Unit::do_step`]); with early return the
    /// time it stopped at is noted in `early`, without it an early return is an error.
    fn c_do_step(&mut self, t: f64, h: f64) -> fmi3Status {
        // The C `bool` out-arguments are read back as bytes (nonzero = true), so
        // an FMU that writes another value than 0 or 1 cannot make an invalid `bool`.
        let (mut event, mut terminate, mut early) = (0u8, 0u8, 0u8);
        let mut last = t;
        let b = |x: &mut u8| x as *mut u8 as *mut bool;
        self.terminate = false;
        self.event_at = None;
        self.early = None;
        // SAFETY: live instance; the out-pointers point to valid one-byte locals
        // (C `bool` is one byte) and an f64. The intermediate-update callback locks
        // the environment's interpolation, which is not locked during the call.
        if let Ok(mut ip) = self.env.interpolation.lock() {
            ip.t0 = Some(t);
        }
        let Some(do_step) = self.fns.do_step else {
            self.note("fmi3DoStep is not exported (a model-exchange-only FMU)".into());
            return FMI3_ERROR;
        };
        let s = unsafe { do_step(self.inst, t, h, false, b(&mut event), b(&mut terminate), b(&mut early), &mut last) };
        // The derivatives hold for this step only (as fmi2SetRealInputDerivatives').
        if let Ok(mut ip) = self.env.interpolation.lock() {
            ip.t0 = None;
            for c in &mut ip.taylor {
                c[1..].fill(0.0);
            }
        }
        let (event, terminate, early) = (event != 0, terminate != 0, early != 0);
        if s > fmi3::FMI3_WARNING {
            return s;
        }
        if terminate {
            self.terminate = true;
            self.note(format!("fmi3DoStep from t = {t} s returned terminateSimulation = true"));
            return fmi3::FMI3_DISCARD;
        }
        if early && !self.options.early_return {
            self.note(format!(
                "fmi3DoStep from t = {t} s returned early at t = {last} s although the master instantiated it with earlyReturnAllowed = false"
            ));
            return FMI3_ERROR;
        }
        let end = if early { last } else { t + h };
        if early {
            self.early = Some(last);
        }
        // Without event mode `eventHandlingNeeded` is ignored (FMI 3.0.2 sec. 4.2.4).
        if event && self.options.event_mode {
            self.event_at = Some(end);
        }
        s
    }

    /// The event iteration at time `at` (FMI 3.0.2 section 4.3.3): with
    /// `enter`, `fmi3EnterEventMode` first (after initialization the FMU is in
    /// event mode already); `fmi3UpdateDiscreteStates` until
    /// `discreteStatesNeedUpdate` is false or `terminateSimulation` is set;
    /// then `fmi3EnterStepMode`, also after a stop request, so that the unit
    /// is in step mode whenever the master holds it. `Ok(true)`: the unit
    /// asked to end the simulation.
    fn event_iteration(&mut self, s: &mut Site, enter: bool, at: f64) -> Result<bool, CallError> {
        let Some(ev) = self.events else {
            // Instantiation binds the functions whenever event mode is on.
            self.note("event mode without the event-mode functions".into());
            return Err(failed(s, "fmi3EnterEventMode", FailStatus::Error, &self.env.sink));
        };
        if enter {
            // SAFETY: live instance in step mode (after fmi3DoStep returned eventHandlingNeeded).
            self.timed(s, "fmi3EnterEventMode", |l| unsafe { (ev.enter_event_mode)(l.inst) })?;
        }
        let mut terminate = false;
        let mut converged = false;
        for _ in 0..super::me::MAX_EVENT_ITERATIONS {
            let d = self.update_discrete_states(s, ev.update_discrete_states)?;
            if d.terminate {
                terminate = true;
                converged = true;
                break;
            }
            if !d.needs_update {
                converged = true;
                break;
            }
        }
        if !converged {
            self.note(format!(
                "the event iteration at t = {at} s did not end: fmi3UpdateDiscreteStates still returned discreteStatesNeedUpdate = true after {} calls",
                super::me::MAX_EVENT_ITERATIONS
            ));
            return Err(failed(s, "fmi3UpdateDiscreteStates", FailStatus::Error, &self.env.sink));
        }
        // SAFETY: live instance in event mode.
        self.timed(s, "fmi3EnterStepMode", |l| unsafe { (ev.enter_step_mode)(l.inst) })?;
        Ok(terminate)
    }

    /// One `fmi3UpdateDiscreteStates` (`f`: bound for co-simulation's event
    /// mode, or for model exchange, [`super::me3`]) with its flags: the one
    /// place this master makes the call. The instance must be in event mode.
    pub(super) fn update_discrete_states(&mut self, s: &mut Site, f: fmi3::UpdateDiscreteStates) -> Result<DiscreteStates, CallError> {
        // The C `bool` out-arguments read back as bytes (nonzero = true), as fmi3DoStep's.
        let (mut needs, mut term, mut nominals, mut values, mut defined) = (0u8, 0u8, 0u8, 0u8, 0u8);
        let mut next = 0.0f64;
        let b = |x: &mut u8| x as *mut u8 as *mut bool;
        // SAFETY: live instance in event mode; every out-pointer points to a
        // valid one-byte local (C `bool`) or an f64 local.
        self.timed(s, "fmi3UpdateDiscreteStates", |l| unsafe {
            f(l.inst, b(&mut needs), b(&mut term), b(&mut nominals), b(&mut values), b(&mut defined), &mut next)
        })?;
        Ok(DiscreteStates {
            needs_update: needs != 0,
            terminate: term != 0,
            nominals_changed: nominals != 0,
            values_changed: values != 0,
            next_event_time: (defined != 0).then_some(next),
        })
    }

    /// Whether the last `fmi3DoStep` asked to end the simulation.
    fn terminate_requested(&self) -> bool {
        self.terminate
    }

    /// `fmi3GetFMUState` into `slot` (a non-NULL state is updated in place).
    fn c_save_state(&mut self, slot: usize) -> fmi3Status {
        let Some(f) = self.fns.get_fmu_state else {
            self.note("fmi3GetFMUState is not exported".into());
            return FMI3_ERROR;
        };
        while self.states.len() <= slot {
            self.states.push(std::ptr::null_mut());
        }
        // The values the interpolation starts from are part of the FMU's state (its inputs).
        if let Ok(ip) = self.env.interpolation.lock() {
            while self.saved_inputs.len() <= slot {
                self.saved_inputs.push(Vec::new());
            }
            self.saved_inputs[slot].clear();
            self.saved_inputs[slot].extend(ip.taylor.iter().map(|c| c[0]));
        }
        // SAFETY: live instance; the slot holds NULL or a state this instance gave us.
        unsafe { f(self.inst, &mut self.states[slot]) }
    }

    /// `fmi3SetFMUState` of the state in `slot`.
    fn c_restore_state(&mut self, slot: usize) -> fmi3Status {
        let Some(f) = self.fns.set_fmu_state else {
            self.note("fmi3SetFMUState is not exported".into());
            return FMI3_ERROR;
        };
        let state = self.states.get(slot).copied().unwrap_or(std::ptr::null_mut());
        if state.is_null() {
            self.note(format!("no FMU state saved in slot {slot}"));
            return FMI3_ERROR;
        }
        if let (Ok(mut ip), Some(saved)) = (self.env.interpolation.lock(), self.saved_inputs.get(slot)) {
            for (c, &x) in ip.taylor.iter_mut().zip(saved) {
                c[0] = x;
            }
        }
        // SAFETY: live instance; `state` was created by fmi3GetFMUState of this instance.
        unsafe { f(self.inst, state) }
    }
}

/// The FMU's value references for the variables `idx` of `vrs` (an array
/// once for all its elements there; `array_len`: the number of elements of
/// each array of the view, by its value reference), the number of values they
/// hold (FMI 3.0's serialization: a scalar one, an array all its elements
/// row-major), and where each variable's value is among them. A reference
/// that names an element of no array, an element past its array's end or a
/// whole array is an error naming it (the master's view never makes one: a
/// wrong request to a host could).
fn layout(array_len: &HashMap<u32, u32>, vrs: &[VarRef], idx: &[usize]) -> Result<(Vec<u32>, usize, Vec<usize>), String> {
    let (mut fmu_vrs, mut n, mut at) = (Vec::with_capacity(idx.len()), 0, Vec::with_capacity(idx.len()));
    let mut array_at: Vec<(u32, usize)> = Vec::new();
    for &i in idx {
        let r = vrs[i];
        match (r.element, array_len.get(&r.vr)) {
            (Some(k), Some(&len)) if k < len => {
                let start = match array_at.iter().find(|(vr, _)| *vr == r.vr) {
                    Some(&(_, start)) => start,
                    None => {
                        fmu_vrs.push(r.vr);
                        array_at.push((r.vr, n));
                        n += len as usize;
                        n - len as usize
                    }
                };
                at.push(start + k as usize);
            }
            (Some(_), Some(&len)) => return Err(format!("{r} is past the end of its array of {len} elements")),
            (Some(_), None) => return Err(format!("{r} is an element, but value reference {} is no array", r.vr)),
            (None, Some(&len)) => return Err(format!("{r} is an array of {len} elements: name one of its elements")),
            (None, None) => {
                fmu_vrs.push(r.vr);
                at.push(n);
                n += 1;
            }
        }
    }
    Ok((fmu_vrs, n, at))
}

/// A directional derivative of scalars and array elements as the whole-array
/// call `fmi3GetDirectionalDerivative` takes (FMI 3.0.2 section 2.2.11: the
/// unknowns and knowns are the FMU's variables, an array with all its
/// elements, and seed and sensitivity are serialized over the elements,
/// row-major). The knowns' seed is 0 on every element not asked for (so the
/// sensitivities are the same linear combination of the Jacobian's columns
/// the caller asked for); the caller's sensitivities are picked out of the
/// FMU's. Without array elements this is the caller's call unchanged.
struct WholeArrays {
    /// The FMU's value references of the unknowns (each array once).
    unknowns: Vec<u32>,
    /// The FMU's value references of the knowns (each array once).
    knowns: Vec<u32>,
    /// The seed over the knowns' values.
    seed: Vec<f64>,
    /// The number of values of the unknowns (the length of the sensitivity).
    sensitivities: usize,
    /// Where each asked unknown is in the sensitivity.
    at: Vec<usize>,
}

impl WholeArrays {
    /// The call for `out = J[unknowns, knowns] * seed` (`array_len`: the
    /// view's arrays' lengths, by value reference). A known named twice
    /// gets the sum of its seeds (the derivative is linear in the seed).
    fn of(array_len: &HashMap<u32, u32>, unknowns: &[VarRef], knowns: &[VarRef], seed: &[f64]) -> Result<WholeArrays, String> {
        let (unknowns_fmu, sensitivities, at) = layout(array_len, unknowns, &(0..unknowns.len()).collect::<Vec<_>>())?;
        let (knowns_fmu, n_seed, seed_at) = layout(array_len, knowns, &(0..knowns.len()).collect::<Vec<_>>())?;
        let mut whole_seed: Vec<Option<f64>> = vec![None; n_seed];
        for (&k, &x) in seed_at.iter().zip(seed) {
            whole_seed[k] = Some(whole_seed[k].map_or(x, |y| y + x));
        }
        Ok(WholeArrays {
            unknowns: unknowns_fmu,
            knowns: knowns_fmu,
            seed: whole_seed.into_iter().map(|x| x.unwrap_or(0.0)).collect(),
            sensitivities,
            at,
        })
    }

    /// The asked unknowns' values out of the FMU's `sensitivity` into `out`.
    fn pick(&self, sensitivity: &[f64], out: &mut [f64]) {
        for (o, &k) in out.iter_mut().zip(&self.at) {
            *o = sensitivity[k];
        }
    }
}

/// A master-side value (`f64`, `i32`, `i64`, `u64`, `bool`) kept as 64 bits
/// in the copy of an array's last values (exact for all).
trait Bits {
    fn to_bits64(self) -> u64;
    fn from_bits64(x: u64) -> Self;
}
impl Bits for f64 {
    fn to_bits64(self) -> u64 {
        self.to_bits()
    }
    fn from_bits64(x: u64) -> Self {
        f64::from_bits(x)
    }
}
impl Bits for i64 {
    fn to_bits64(self) -> u64 {
        self as u64
    }
    fn from_bits64(x: u64) -> Self {
        x as i64
    }
}
impl Bits for i32 {
    fn to_bits64(self) -> u64 {
        i64::from(self).to_bits64()
    }
    fn from_bits64(x: u64) -> Self {
        // Only bits this impl wrote (an i32 sign-extended) are read back.
        i64::from_bits64(x) as i32
    }
}
impl Bits for u64 {
    fn to_bits64(self) -> u64 {
        self
    }
    fn from_bits64(x: u64) -> Self {
        x
    }
}
impl Bits for bool {
    fn to_bits64(self) -> u64 {
        u64::from(self)
    }
    fn from_bits64(x: u64) -> Self {
        x != 0
    }
}

impl Drop for Local3 {
    fn drop(&mut self) {
        self.free_states();
        // SAFETY: `inst` came from fmi3InstantiateCoSimulation and is freed exactly
        // once; the sink is dropped after this (fields drop after `drop`).
        unsafe { (self.fns.free_instance)(self.inst) };
    }
}

impl Local3 {
    /// Make one FMI 3.0 call `f`, timed and checked under its name `call`.
    fn timed(&mut self, s: &mut Site, call: &'static str, f: impl FnOnce(&mut Local3) -> fmi3Status) -> Result<(), CallError> {
        let t = s.stats.clock();
        let st = f(self);
        checked(s, call, st, t, &self.env.sink)
    }
}

/// The FMI 3.0 calls as the one unit interface: each status checked under its
/// `fmi3*` name ([`checked`]).
impl Unit for Local3 {
    fn setup_experiment(&mut self, _s: &mut Site, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<(), CallError> {
        // FMI 3.0 passes these to fmi3EnterInitializationMode.
        self.experiment = (tolerance, start, stop);
        Ok(())
    }
    fn enter_initialization_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.timed(s, "fmi3EnterInitializationMode", |l| l.c_enter_initialization_mode())
    }
    fn exit_initialization_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.timed(s, "fmi3ExitInitializationMode", |l| l.c_exit_initialization_mode())?;
        if self.options.event_mode {
            // The FMU is in event mode now: the initial event iteration, then step mode.
            let start = self.experiment.1;
            if self.event_iteration(s, false, start)? {
                self.note(format!("fmi3UpdateDiscreteStates in the initial event iteration at t = {start} s returned terminateSimulation = true"));
                return Err(failed(s, "fmi3UpdateDiscreteStates", FailStatus::Error, &self.env.sink));
            }
        }
        Ok(())
    }
    fn terminate(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.timed(s, "fmi3Terminate", |l| l.c_terminate())
    }
    fn get_real(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [f64]) -> Result<(), CallError> {
        self.timed(s, "fmi3GetFloat64", |l| l.c_get_real(vrs, out))
    }
    fn get_integer(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [i32]) -> Result<(), CallError> {
        self.timed(s, "fmi3GetInt32", |l| l.c_get_integer(vrs, out))
    }
    fn get_boolean(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [bool]) -> Result<(), CallError> {
        self.timed(s, "fmi3GetBoolean", |l| l.c_get_boolean(vrs, out))
    }
    fn get_string(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [String]) -> Result<(), CallError> {
        self.timed(s, "fmi3GetString", |l| l.c_get_string(vrs, out))
    }
    fn set_real(&mut self, s: &mut Site, vrs: &[VarRef], values: &[f64]) -> Result<(), CallError> {
        self.timed(s, "fmi3SetFloat64", |l| l.c_set_real(vrs, values))
    }
    fn get_int64(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [i64]) -> Result<(), CallError> {
        self.timed(s, "fmi3GetInt64", |l| l.c_get_int64(vrs, out))
    }
    fn get_uint64(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [u64]) -> Result<(), CallError> {
        self.timed(s, "fmi3GetUInt64", |l| l.c_get_uint64(vrs, out))
    }
    fn get_binary(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [Vec<u8>]) -> Result<(), CallError> {
        self.timed(s, "fmi3GetBinary", |l| l.c_get_binary(vrs, out))
    }
    fn set_int64(&mut self, s: &mut Site, vrs: &[VarRef], values: &[i64]) -> Result<(), CallError> {
        self.timed(s, "fmi3SetInt64", |l| l.c_set_int64(vrs, values))
    }
    fn set_uint64(&mut self, s: &mut Site, vrs: &[VarRef], values: &[u64]) -> Result<(), CallError> {
        self.timed(s, "fmi3SetUInt64", |l| l.c_set_uint64(vrs, values))
    }
    fn set_binary(&mut self, s: &mut Site, vrs: &[VarRef], values: &[&[u8]]) -> Result<(), CallError> {
        self.timed(s, "fmi3SetBinary", |l| l.c_set_binary(vrs, values))
    }
    fn set_integer(&mut self, s: &mut Site, vrs: &[VarRef], values: &[i32]) -> Result<(), CallError> {
        self.timed(s, "fmi3SetInt32", |l| l.c_set_integer(vrs, values))
    }
    fn set_boolean(&mut self, s: &mut Site, vrs: &[VarRef], values: &[bool]) -> Result<(), CallError> {
        self.timed(s, "fmi3SetBoolean", |l| l.c_set_boolean(vrs, values))
    }
    fn set_string(&mut self, s: &mut Site, vrs: &[VarRef], values: &[&str]) -> Result<(), CallError> {
        self.timed(s, "fmi3SetString", |l| l.c_set_string(vrs, values))
    }
    fn set_real_input_derivatives(&mut self, s: &mut Site, vrs: &[VarRef], orders: &[i32], values: &[f64]) -> Result<(), CallError> {
        // FMI 3.0 has no such call: the derivatives are kept for the intermediate
        // updates of the next step (counted as `fmi3IntermediateUpdate`).
        self.timed(s, "fmi3IntermediateUpdate", |l| l.c_set_real_input_derivatives(vrs, orders, values))
    }
    fn directional_derivative(&mut self, s: &mut Site, unknowns: &[VarRef], knowns: &[VarRef], seed: &[f64], out: &mut [f64]) -> Result<(), CallError> {
        self.timed(s, "fmi3GetDirectionalDerivative", |l| l.c_directional_derivative(unknowns, knowns, seed, out))
    }
    fn do_step(&mut self, s: &mut Site, t: f64, h: f64) -> Result<(), CallError> {
        self.timed(s, "fmi3DoStep", |l| l.c_do_step(t, h))?;
        if let Some(at) = self.event_at.take() {
            if self.event_iteration(s, true, at)? {
                // The step is done (events handled); the unit asks to stop after it.
                self.terminate = true;
                self.note(format!("fmi3UpdateDiscreteStates at t = {at} s returned terminateSimulation = true"));
                return Err(failed(s, "fmi3UpdateDiscreteStates", FailStatus::Discard, &self.env.sink));
            }
        }
        Ok(())
    }
    fn terminated(&mut self, _s: &mut Site) -> bool {
        self.terminate_requested()
    }
    fn early_return(&self) -> Option<f64> {
        self.early
    }
    fn save_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError> {
        self.timed(s, "fmi3GetFMUState", |l| l.c_save_state(slot))
    }
    fn restore_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError> {
        self.timed(s, "fmi3SetFMUState", |l| l.c_restore_state(slot))
    }
    fn free_states(&mut self) {
        let Some(free) = self.fns.free_fmu_state else {
            return;
        };
        for st in &mut self.states {
            if !st.is_null() {
                // SAFETY: the state belongs to this live instance and is freed once.
                unsafe { free(self.inst, st) };
                *st = std::ptr::null_mut();
            }
        }
    }
    fn can_roll_back(&self) -> bool {
        self.fmu.can_roll_back()
    }
    fn take_recent(&self) -> Vec<LogMessage> {
        self.env.sink.take_recent()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // A model the way FMI 3.0.2 section 2.2.11 serializes it: the FMU's
    // variables (value reference, number of values) and its Jacobian over the
    // serialized values. Knowns: scalar `s` (vr 1), array `x` (vr 11, 3
    // elements), array `u` (vr 9, 2); unknowns: array `der_x` (vr 12, 3), scalar
    // `z` (vr 20). Written by hand, independently of `WholeArrays`.
    const KNOWNS: [(u32, usize); 3] = [(1, 1), (11, 3), (9, 2)];
    const UNKNOWNS: [(u32, usize); 2] = [(12, 3), (20, 1)];
    // Rows der_x[1..3], z; columns s, x[1..3], u[1..2].
    const J: [[f64; 6]; 4] = [
        [0.5, -1.0, 2.0, 0.25, 1.0, 0.0],
        [0.0, 3.0, -4.0, 5.0, 0.0, 1.0],
        [-0.5, 0.125, 6.0, -7.0, 2.0, -2.0],
        [1.5, 8.0, 0.0, -9.0, 0.0, 3.0],
    ];

    /// The offsets of a variable's values in the serialized vector of `vars`.
    fn offset(vars: &[(u32, usize)], vr: u32) -> (usize, usize) {
        let mut at = 0;
        for &(v, n) in vars {
            if v == vr {
                return (at, n);
            }
            at += n;
        }
        panic!("no variable {vr}")
    }

    /// The FMU's side of `fmi3GetDirectionalDerivative`: the lengths must be
    /// those of the serialization, as the standard asks.
    fn fmu_call(unknowns: &[u32], knowns: &[u32], seed: &[f64], sensitivity: &mut [f64]) {
        let n_seed: usize = knowns.iter().map(|&k| offset(&KNOWNS, k).1).sum();
        let n_sens: usize = unknowns.iter().map(|&u| offset(&UNKNOWNS, u).1).sum();
        assert_eq!((seed.len(), sensitivity.len()), (n_seed, n_sens), "serialized lengths");
        let mut row = 0;
        for &u in unknowns {
            let (u0, un) = offset(&UNKNOWNS, u);
            for ui in 0..un {
                let mut col = 0;
                let mut acc = 0.0;
                for &k in knowns {
                    let (k0, kn) = offset(&KNOWNS, k);
                    for ki in 0..kn {
                        acc += J[u0 + ui][k0 + ki] * seed[col];
                        col += 1;
                    }
                }
                sensitivity[row] = acc;
                row += 1;
            }
        }
    }

    /// The master's view of the arrays: x (vr 11) 3 elements, u (9) 2, der_x (12) 3.
    fn arrays() -> HashMap<u32, u32> {
        HashMap::from([(11, 3), (9, 2), (12, 3)])
    }

    /// Element `k` (0-based) of the array `vr`.
    fn el(vr: u32, k: u32) -> VarRef {
        VarRef { vr, element: Some(k) }
    }

    fn sc(vrs: &[u32]) -> Vec<VarRef> {
        vrs.iter().map(|&vr| VarRef::scalar(vr)).collect()
    }

    fn directional(unknowns: &[VarRef], knowns: &[VarRef], seed: &[f64]) -> (WholeArrays, Vec<f64>) {
        let whole = WholeArrays::of(&arrays(), unknowns, knowns, seed).unwrap();
        let mut sensitivity = vec![f64::NAN; whole.sensitivities];
        fmu_call(&whole.unknowns, &whole.knowns, &whole.seed, &mut sensitivity);
        let mut out = vec![f64::NAN; unknowns.len()];
        whole.pick(&sensitivity, &mut out);
        (whole, out)
    }

    #[test]
    fn array_elements_are_differentiated_through_whole_arrays() {
        // Each column of d(der_x)/dx, one element of x seeded: J's entries
        // exactly (the seed's other elements are 0, so nothing else adds in).
        for j in 0..3u32 {
            let (whole, out) = directional(&[el(12, 0), el(12, 1), el(12, 2)], &[el(11, j)], &[1.0]);
            assert_eq!((whole.unknowns.clone(), whole.knowns.clone()), (vec![12], vec![11]));
            let mut seed = vec![0.0; 3];
            seed[j as usize] = 1.0;
            assert_eq!(whole.seed, seed);
            let column: Vec<f64> = (0..3).map(|i| J[i][1 + j as usize]).collect();
            assert_eq!(out, column, "column x[{}]", j + 1);
        }
        // Mixed scalars and elements, in any order, with seeds: by hand from J,
        // der_x[2] = 5 * 1 + 0 * 2 + 0 * (-3) = 5 (x[3], s, u[1]);
        // z = -9 * 1 + 1.5 * 2 + 0 * (-3) = -6.
        let (whole, out) = directional(&[el(12, 1), VarRef::scalar(20)], &[el(11, 2), VarRef::scalar(1), el(9, 0)], &[1.0, 2.0, -3.0]);
        assert_eq!((whole.unknowns.clone(), whole.knowns.clone()), (vec![12, 20], vec![11, 1, 9]));
        assert_eq!(whole.seed, [0.0, 0.0, 1.0, 2.0, -3.0, 0.0]);
        assert_eq!(out, [5.0, -6.0]);
        // One element named twice gets the sum of its seeds: z by u[2] (3) with
        // seed 0.5 + 1.5 = 2 is 6; der_x[3] by u[2] (-2) times 2 is -4.
        let (_, out) = directional(&[VarRef::scalar(20), el(12, 2)], &[el(9, 1), el(9, 1)], &[0.5, 1.5]);
        assert_eq!(out, [6.0, -4.0]);
        // Scalars only: the call as asked, unchanged.
        let w = WholeArrays::of(&HashMap::new(), &sc(&[20, 21]), &sc(&[1, 2]), &[0.25, -0.5]).unwrap();
        assert_eq!((w.unknowns, w.knowns, w.seed, w.sensitivities, w.at), (vec![20, 21], vec![1, 2], vec![0.25, -0.5], 2, vec![0, 1]));
    }

    #[test]
    fn a_reference_that_does_not_fit_the_arrays_is_refused_naming_it() {
        // x (vr 11) has 3 elements: offset 3 is past its end; vr 20 is a
        // scalar, so it has no element 0; x named without an element is a whole array.
        let a = arrays();
        assert_eq!(layout(&a, &[el(11, 3)], &[0]).unwrap_err(), "vr 11 [3] is past the end of its array of 3 elements");
        assert_eq!(layout(&a, &[el(20, 0)], &[0]).unwrap_err(), "vr 20 [0] is an element, but value reference 20 is no array");
        assert_eq!(layout(&a, &[VarRef::scalar(11)], &[0]).unwrap_err(), "vr 11 is an array of 3 elements: name one of its elements");
        // The elements of one array in any order: the array once, each value at its offset.
        assert_eq!(layout(&a, &[el(11, 2), VarRef::scalar(1), el(11, 0)], &[0, 1, 2]).unwrap(), (vec![11, 1], 4, vec![2, 3, 0]));
    }
}
