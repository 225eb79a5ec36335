//! The FMI 3.0 co-simulation functions over the state machine of [`super`]:
//! one `fmi3_*` function per C function, called by the shims
//! [`crate::export_fmu!`] generates; most are one call into the body both
//! versions share (in [`super`] and [`super::values`]), and what is FMI 3.0's
//! own is here: instantiation, the experiment in initialization mode, the
//! intermediate-update sampling of `fmi3DoStep`, the refused functions.
//!
//! The unit's variables map onto FMI 3.0 types as the model description
//! declares them ([`crate::xml`]): `Real` is `Float64`, `Integer` `Int32`,
//! `Boolean` `Boolean` (a C `bool`), `String` `String`; the independent
//! variable `time` (its value reference is [`super::Exported::time_vr`]) reads
//! as the instance's time and cannot be set. Every variable is a scalar, so
//! `nValues` must equal `nValueReferences`. A getter or setter of a type the
//! unit has no variables of (`Float32`, `Int8`, ..., `Binary`, `Clock`) refuses
//! every value reference, as for a type mismatch.
//!
//! What differs from FMI 2.0 beside the signatures: `fmi3EnterInitializationMode`
//! takes the experiment (FMI 2.0's `fmi2SetupExperiment`); `fmi3DoStep` never
//! returns early and never asks for event handling, and reports a unit's
//! request to terminate as `fmi3OK` with `terminateSimulation` (FMI 2.0:
//! `fmi2Discard` and `fmi2Terminated`); input derivatives do not exist in FMI
//! 3.0, so a unit that interpolates inputs (FMI 2.0 `canInterpolateInputs`)
//! declares `providesIntermediateUpdate` and its continuous Real inputs
//! `intermediateUpdate="true"`, and `fmi3DoStep` from t by h first calls the
//! importer's intermediate-update callback at t + h/2 and t + h (intermediate
//! update mode, `intermediateVariableSetRequested`; no intermediate outputs,
//! no early return) for the input values there. The quadratic through the
//! values at t, t + h/2 and t + h gives the unit the input derivatives an FMI
//! 2.0 master would pass (exactly, for an importer that interpolates by
//! polynomials of degree <= 2). An importer without a callback, or that sets
//! nothing, gets inputs held over the step, as from an FMI 2.0 master that
//! passes no derivatives. Refused with `fmi3Error` and a logged
//! message: instantiation with `eventModeUsed` (the FMU has no event mode),
//! event mode, configuration mode, clocks, adjoint derivatives and
//! per-element dependencies (none is declared in the model description).
//!
//! Architecture invariant: as [`super`]: unit code never sees a raw pointer;
//! every pointer from the caller is checked for null before use, and C
//! `bool` arrays are read as bytes.

use super::values::{self, scalar_sizes, Want};
use super::*;
use crate::spec::VarSpec;
pub use super::values::{
    read_boolean, read_float64, read_int32, read_none, value_boolean, value_float64, value_int32, value_none, value_string, Target, Type3,
    Value,
};

/// `fmi3Get<Type>` for a value type `T`: `read` gives the value of each target.
///
/// # Safety
/// `vr` valid for `n_vr` elements, `values` for `n_values`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn fmi3_get<U: Unit, T>(
    c: *mut c_void,
    func: &'static str,
    want: Type3,
    vr: *const u32,
    n_vr: usize,
    values: *mut T,
    n_values: usize,
    read: impl Fn(&Store, f64, Target) -> T,
) -> fmi2Status {
    // SAFETY: the caller's contract, passed on.
    unsafe { values::get_values::<U, T>(c, func, Want::Fmi3(want), vr, n_vr, values, n_values, read) }
}

/// `fmi3GetString`: the strings stay valid until the next `fmi3GetString` on this instance.
///
/// # Safety
/// `vr` valid for `n_vr` elements, `values` for `n_values`.
pub unsafe fn fmi3_get_string<U: Unit>(c: *mut c_void, vr: *const u32, n_vr: usize, values: *mut *const c_char, n_values: usize) -> fmi2Status {
    // SAFETY: the caller's contract, passed on.
    unsafe { values::get_strings::<U>(c, "fmi3GetString", Want::Fmi3(Type3::String), vr, n_vr, values, n_values) }
}

/// `fmi3Set<Type>`: `value` checks and converts each element (with the
/// variable it goes to); nothing is written unless every element is accepted.
///
/// # Safety
/// `vr` valid for `n_vr` elements, `values` for `n_values`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn fmi3_set<U: Unit, T: Copy>(
    c: *mut c_void,
    func: &'static str,
    want: Type3,
    vr: *const u32,
    n_vr: usize,
    values: *const T,
    n_values: usize,
    value: unsafe fn(&VarSpec, T) -> Result<Value, String>,
) -> fmi2Status {
    // SAFETY: the caller's contract, passed on.
    unsafe { values::set_values::<U, T>(c, func, Want::Fmi3(want), vr, n_vr, values, n_values, value) }
}

/// `fmi3InstantiateCoSimulation`: refuses `eventModeUsed` (the FMU declares no
/// event mode); `earlyReturnAllowed` and the intermediate variables are
/// accepted and unused (steps never return early); the intermediate-update
/// callback is kept for the input samples of `fmi3DoStep`.
///
/// # Safety
/// Strings null or NUL-terminated.
#[allow(clippy::too_many_arguments)]
pub unsafe fn fmi3_instantiate_co_simulation<U: Unit>(
    instance_name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    env: *mut c_void,
    logger: Option<sys3::fmi3LogMessageCallback>,
    intermediate_update: Option<sys3::fmi3IntermediateUpdateCallback>,
) -> *mut c_void {
    instantiate_guarded("fmi3InstantiateCoSimulation", || {
        let exported = exported::<U>();
        // SAFETY: strings per the FMI calling convention.
        let name = unsafe { c_str(instance_name) }.unwrap_or_default();
        let logger = logger.map_or(Logger::None, Logger::Fmi3);
        let mut inst = Instance::<U>::new(Api::Fmi3, &name, logger, env as usize, logging_on);
        let func = "fmi3InstantiateCoSimulation";
        if let Err(msg) = inst.check_name_and_spec(instance_name.is_null()) {
            return inst.refuse(func, &msg);
        }
        if event_mode_used {
            return inst.refuse(func, "eventModeUsed: this FMU has no event mode (hasEventMode=\"false\")");
        }
        inst.intermediate_update = intermediate_update;
        // SAFETY: per the FMI calling convention.
        match unsafe { c_str(token) } {
            Some(t) if t == exported.token3 => {}
            Some(t) => return inst.refuse(func, &format!("instantiationToken `{t}` does not match this FMU's `{}`", exported.token3)),
            None => return inst.refuse(func, "instantiationToken is null"),
        }
        // SAFETY: per the FMI calling convention. FMI 3.0 passes a path, not a URI.
        if let Some(dir) = unsafe { c_str(resource_path) }.filter(|d| !d.is_empty()) {
            inst.ctx.resource_dir = Some(std::path::PathBuf::from(dir));
        }
        inst.register()
    })
}

/// `fmi3InstantiateModelExchange` (and scheduled execution): this FMU is co-simulation only; null.
///
/// # Safety
/// `instance_name` null or NUL-terminated.
pub unsafe fn fmi3_instantiate_other<U: Unit>(instance_name: *const c_char, env: *mut c_void, logger: Option<sys3::fmi3LogMessageCallback>, func: &str) -> *mut c_void {
    instantiate_guarded(func, || {
        // SAFETY: per the FMI calling convention.
        let name = unsafe { c_str(instance_name) }.unwrap_or_default();
        let inst = Instance::<U>::new(Api::Fmi3, &name, logger.map_or(Logger::None, Logger::Fmi3), env as usize, true);
        inst.refuse(func, "this FMU supports co-simulation only (fmi3InstantiateCoSimulation)")
    })
}

/// `fmi3SetDebugLogging`.
///
/// # Safety
/// `categories` valid for `n` strings.
pub unsafe fn fmi3_set_debug_logging<U: Unit>(c: *mut c_void, on: bool, n: usize, categories: *const *const c_char) -> fmi2Status {
    // SAFETY: the caller's contract, passed on.
    unsafe { set_debug_logging::<U>(c, Api::Fmi3, "fmi3SetDebugLogging", on, n, categories) }
}

/// `fmi3EnterInitializationMode`: the experiment (FMI 2.0's `fmi2SetupExperiment`), then the unit built from its parameters.
pub fn fmi3_enter_initialization_mode<U: Unit>(c: *mut c_void, tol_defined: bool, tol: f64, start: f64, stop_defined: bool, stop: f64) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi3, "fmi3EnterInitializationMode", |inst| {
        inst.require_mode("fmi3EnterInitializationMode", &[Mode::Instantiated])?;
        inst.setup_experiment(tol_defined.then_some(tol), start, stop_defined.then_some(stop))?;
        inst.enter_initialization()?;
        Ok(FMI2_OK)
    })
}

/// `fmi3ExitInitializationMode`: straight to step mode (no event mode).
pub fn fmi3_exit_initialization_mode<U: Unit>(c: *mut c_void) -> fmi2Status {
    exit_initialization_mode::<U>(c, Api::Fmi3, "fmi3ExitInitializationMode")
}

/// `fmi3Terminate`.
pub fn fmi3_terminate<U: Unit>(c: *mut c_void) -> fmi2Status {
    terminate::<U>(c, Api::Fmi3, "fmi3Terminate")
}

/// `fmi3Reset`: back to the instantiated state with the declared start values (FMU states are kept).
pub fn fmi3_reset<U: Unit>(c: *mut c_void) -> fmi2Status {
    reset::<U>(c, Api::Fmi3, "fmi3Reset")
}

/// A function this FMU does not provide (its capability is declared false, or
/// it belongs to event mode, configuration mode or clocks): `fmi3Error` with the reason.
pub fn fmi3_refused<U: Unit>(c: *mut c_void, func: &'static str, why: &'static str) -> fmi2Status {
    with_instance::<U>(c, Api::Fmi3, func, |_| Err(why.to_string()))
}

/// `fmi3DoStep`: never returns early or asks for event handling; a unit's
/// request to terminate is `fmi3OK` with `terminateSimulation`; a discarded
/// step is `fmi3Discard` with `lastSuccessfulTime` the step's start.
///
/// # Safety
/// The four output pointers valid for one value each (null is refused).
#[allow(clippy::too_many_arguments)]
pub unsafe fn fmi3_do_step<U: Unit>(
    c: *mut c_void,
    t: f64,
    h: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> fmi2Status {
    // The interpolated inputs at t + h/2 and t + h, set by the importer in
    // intermediate update mode; the instance is not locked during the callback,
    // so the importer's fmi3SetFloat64 calls get through.
    let mut sampling: Option<(sys3::fmi3IntermediateUpdateCallback, usize, Vec<(Vr, f64)>)> = None;
    let status = with_instance::<U>(c, Api::Fmi3, "fmi3DoStep", |inst| {
        let Some(callback) = inst.intermediate_update else { return Ok(FMI2_OK) };
        if inst.now.mode != Mode::StepComplete || !(h > 0.0) || !h.is_finite() {
            return Ok(FMI2_OK); // the step itself reports what is wrong
        }
        let spec = inst.spec();
        let start: Vec<(Vr, f64)> =
            spec.variables.iter().filter(|v| spec.interpolates(v)).map(|v| (v.vr, inst.now.store.real(v.vr))).collect();
        if !start.is_empty() {
            inst.now.mode = Mode::IntermediateUpdate;
            sampling = Some((callback, inst.env, start));
        }
        Ok(FMI2_OK)
    });
    if status != FMI2_OK {
        return status;
    }
    let mut samples: Vec<Vec<f64>> = Vec::with_capacity(2);
    if let Some((callback, env, start)) = &sampling {
        for at in [t + 0.5 * h, t + h] {
            let (mut early, mut early_time) = (false, at);
            // SAFETY: the importer's callback with its own environment, as the
            // standard defines it (FMI 3.0 section 4.2.2): set requested, get not
            // allowed, step not finished, no early return; the out-pointers are locals.
            unsafe { callback(*env as *mut c_void, at, true, false, false, false, &mut early, &mut early_time) };
            let mut values = Vec::with_capacity(start.len());
            let status = with_instance::<U>(c, Api::Fmi3, "fmi3DoStep", |inst| {
                values.extend(start.iter().map(|&(r, _)| inst.now.store.real(r)));
                Ok(FMI2_OK)
            });
            if status != FMI2_OK {
                return status;
            }
            samples.push(values);
        }
    }
    with_instance::<U>(c, Api::Fmi3, "fmi3DoStep", |inst| {
        if let Some((_, _, start)) = &sampling {
            inst.now.mode = Mode::StepComplete;
            // u(t + s) = u0 + a s + b s^2 through (0, u0), (h/2, u1), (h, u2):
            // a = (4 u1 - 3 u0 - u2) / h, 2 b = 4 (u0 - 2 u1 + u2) / h^2.
            for (k, &(r, u0)) in start.iter().enumerate() {
                let (u1, u2) = (samples[0][k], samples[1][k]);
                inst.now.store.set_real(r, u0);
                if !(u1.is_finite() && u2.is_finite()) {
                    return Err(format!("the importer set `{}` to {u1} at t + h/2, {u2} at t + h", inst.spec().variables[r.index()].name));
                }
                if u1 != u0 || u2 != u0 {
                    inst.now.store.set_input_derivative(r, 1, (4.0 * u1 - 3.0 * u0 - u2) / h);
                    inst.now.store.set_input_derivative(r, 2, 4.0 * (u0 - 2.0 * u1 + u2) / (h * h));
                }
            }
        }
        // SAFETY: per the FMI calling convention; null pointers are refused here.
        let (event, terminate, early, last) = unsafe {
            (
                slice_mut(event_handling_needed, 1, "eventHandlingNeeded")?,
                slice_mut(terminate_simulation, 1, "terminateSimulation")?,
                slice_mut(early_return, 1, "earlyReturn")?,
                slice_mut(last_successful_time, 1, "lastSuccessfulTime")?,
            )
        };
        event[0] = false;
        early[0] = false;
        terminate[0] = false;
        let stepped = inst.step("fmi3DoStep", t, h);
        last[0] = inst.now.time;
        match stepped? {
            Stepped::Completed => Ok(FMI2_OK),
            Stepped::Discarded => Ok(FMI2_DISCARD),
            Stepped::Terminated => {
                terminate[0] = true;
                Ok(FMI2_OK)
            }
        }
    })
}

fmu_state_functions! {
    Api::Fmi3, u8;
    fmi3_get_fmu_state "fmi3GetFMUState", fmi3_set_fmu_state "fmi3SetFMUState", fmi3_free_fmu_state "fmi3FreeFMUState",
    fmi3_serialized_fmu_state_size "fmi3SerializedFMUStateSize", fmi3_serialize_fmu_state "fmi3SerializeFMUState",
    fmi3_deserialize_fmu_state "fmi3DeserializeFMUState"
}

/// `fmi3GetDirectionalDerivative`: unknowns must be outputs, knowns inputs;
/// `nSeed` must equal `nKnowns` and `nSensitivity` `nUnknowns` (scalars).
///
/// # Safety
/// Arrays valid for their lengths.
#[allow(clippy::too_many_arguments)]
pub unsafe fn fmi3_get_directional_derivative<U: Unit>(
    c: *mut c_void,
    unknowns: *const u32,
    n_unknowns: usize,
    knowns: *const u32,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> fmi2Status {
    let sizes = if n_seed != n_knowns || n_sensitivity != n_unknowns {
        Err(format!("nSeed = {n_seed} for {n_knowns} knowns and nSensitivity = {n_sensitivity} for {n_unknowns} unknowns: every variable of this FMU is a scalar"))
    } else {
        Ok(())
    };
    // SAFETY: the caller's contract, passed on (the lengths used are the checked ones).
    unsafe { get_directional_derivative::<U>(c, unknowns, n_unknowns, knowns, n_knowns, seed, sensitivity, sizes, Api::Fmi3, "fmi3GetDirectionalDerivative") }
}

/// `fmi3GetOutputDerivatives`.
///
/// # Safety
/// Arrays valid for their lengths.
pub unsafe fn fmi3_get_output_derivatives<U: Unit>(c: *mut c_void, vr: *const u32, n_vr: usize, orders: *const i32, values: *mut f64, n_values: usize) -> fmi2Status {
    // SAFETY: the caller's contract, passed on (the lengths used are the checked ones).
    unsafe { get_output_derivatives::<U>(c, vr, n_vr, orders, values, scalar_sizes(n_vr, n_values), Api::Fmi3, "fmi3GetOutputDerivatives") }
}
