//! FMI 3.0 C types (fmi3PlatformTypes.h), the enumerations of
//! fmi3FunctionTypes.h as constants, the callback types, and one
//! function-pointer typedef per FMI 3.0 function of the common,
//! model-exchange and co-simulation interfaces the master calls (FMI 3.0
//! standard, sections 2.3, 3 and 4). As in
//! [`crate::fmi2`], enumerations are plain `c_int` constants, and pointers to
//! callbacks are `Option`s so that NULL is representable.
//!
//! `fmi3Boolean` is the C `bool` of the header (one byte, 0 or 1). An
//! implementation that reads a caller's *array* of `fmi3Boolean` should read
//! bytes ([`fmi3Byte`]) and compare with 0, since a byte other than 0 or 1
//! behind a `*const bool` would be undefined behaviour in Rust.
#![allow(non_camel_case_types)]

use std::os::raw::{c_char, c_int, c_void};

/// `fmi3Instance`: the instance pointer an FMU returns from `fmi3Instantiate*`.
pub type fmi3Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: the importer's pointer, handed back to its callbacks.
pub type fmi3InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`: a saved FMU state.
pub type fmi3FMUState = *mut c_void;
/// `fmi3ValueReference`.
pub type fmi3ValueReference = u32;
/// `fmi3Float32`.
pub type fmi3Float32 = f32;
/// `fmi3Float64`.
pub type fmi3Float64 = f64;
/// `fmi3Int8`.
pub type fmi3Int8 = i8;
/// `fmi3UInt8`.
pub type fmi3UInt8 = u8;
/// `fmi3Int16`.
pub type fmi3Int16 = i16;
/// `fmi3UInt16`.
pub type fmi3UInt16 = u16;
/// `fmi3Int32`.
pub type fmi3Int32 = i32;
/// `fmi3UInt32`.
pub type fmi3UInt32 = u32;
/// `fmi3Int64`.
pub type fmi3Int64 = i64;
/// `fmi3UInt64`.
pub type fmi3UInt64 = u64;
/// `fmi3Boolean`: a C `bool`.
pub type fmi3Boolean = bool;
/// `fmi3Char`.
pub type fmi3Char = c_char;
/// `fmi3String`: a NUL-terminated string.
pub type fmi3String = *const fmi3Char;
/// `fmi3Byte`.
pub type fmi3Byte = u8;
/// `fmi3Binary`: a pointer to bytes (the length travels separately).
pub type fmi3Binary = *const fmi3Byte;
/// `fmi3Clock`: a C `bool` (active or not).
pub type fmi3Clock = bool;

/// `fmi3Status` (see the `FMI3_OK` ... `FMI3_FATAL` constants).
pub type fmi3Status = c_int;
/// `fmi3OK`: all well.
pub const FMI3_OK: fmi3Status = 0;
/// `fmi3Warning`: things are not quite right, but the computation can continue.
pub const FMI3_WARNING: fmi3Status = 1;
/// `fmi3Discard`: for `fmi3DoStep`, the step was not (fully) computed.
pub const FMI3_DISCARD: fmi3Status = 2;
/// `fmi3Error`: the instance cannot continue.
pub const FMI3_ERROR: fmi3Status = 3;
/// `fmi3Fatal`: the computations of all instances are corrupted.
pub const FMI3_FATAL: fmi3Status = 4;

/// `fmi3DependencyKind` (of `fmi3GetVariableDependencies`).
pub type fmi3DependencyKind = c_int;
/// `fmi3Independent`.
pub const FMI3_INDEPENDENT: fmi3DependencyKind = 0;
/// `fmi3Constant`.
pub const FMI3_CONSTANT: fmi3DependencyKind = 1;
/// `fmi3Fixed`.
pub const FMI3_FIXED: fmi3DependencyKind = 2;
/// `fmi3Tunable`.
pub const FMI3_TUNABLE: fmi3DependencyKind = 3;
/// `fmi3Discrete`.
pub const FMI3_DISCRETE: fmi3DependencyKind = 4;
/// `fmi3Dependent`.
pub const FMI3_DEPENDENT: fmi3DependencyKind = 5;

/// `fmi3IntervalQualifier` (of the clock interval functions).
pub type fmi3IntervalQualifier = c_int;

/// `fmi3GetVersion()` of FMI 3.0.
pub const VERSION: &std::ffi::CStr = c"3.0";

/// `fmi3LogMessageCallback(instanceEnvironment, status, category, message)`:
/// not variadic, `message` is plain text.
pub type fmi3LogMessageCallback = unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
/// `fmi3IntermediateUpdateCallback(instanceEnvironment, intermediateUpdateTime,
/// intermediateVariableSetRequested, intermediateVariableGetAllowed,
/// intermediateStepFinished, canReturnEarly, &earlyReturnRequested, &earlyReturnTime)`.
pub type fmi3IntermediateUpdateCallback = unsafe extern "C" fn(
    fmi3InstanceEnvironment,
    fmi3Float64,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
);

/// `fmi3GetVersion`.
pub type GetVersion = unsafe extern "C" fn() -> *const c_char;
/// `fmi3SetDebugLogging(instance, loggingOn, nCategories, categories)`.
pub type SetDebugLogging = unsafe extern "C" fn(fmi3Instance, fmi3Boolean, usize, *const fmi3String) -> fmi3Status;
/// `fmi3InstantiateCoSimulation(instanceName, instantiationToken, resourcePath,
/// visible, loggingOn, eventModeUsed, earlyReturnAllowed,
/// requiredIntermediateVariables, nRequiredIntermediateVariables,
/// instanceEnvironment, logMessage, intermediateUpdate)`.
pub type InstantiateCoSimulation = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *const fmi3ValueReference,
    usize,
    fmi3InstanceEnvironment,
    Option<fmi3LogMessageCallback>,
    Option<fmi3IntermediateUpdateCallback>,
) -> fmi3Instance;
/// `fmi3InstantiateModelExchange(instanceName, instantiationToken, resourcePath,
/// visible, loggingOn, instanceEnvironment, logMessage)`.
pub type InstantiateModelExchange = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3InstanceEnvironment,
    Option<fmi3LogMessageCallback>,
) -> fmi3Instance;
/// `fmi3FreeInstance`.
pub type FreeInstance = unsafe extern "C" fn(fmi3Instance);
/// `fmi3EnterInitializationMode(instance, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime)`.
pub type EnterInitializationMode =
    unsafe extern "C" fn(fmi3Instance, fmi3Boolean, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Float64) -> fmi3Status;
/// `fmi3ExitInitializationMode`, `fmi3EnterEventMode`, `fmi3Terminate`, `fmi3Reset`,
/// `fmi3EnterConfigurationMode`, `fmi3ExitConfigurationMode`, `fmi3EnterStepMode`,
/// `fmi3EvaluateDiscreteStates`: an instance in, a status out.
pub type InstanceFn = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
/// `fmi3Get<Type>(instance, valueReferences, nValueReferences, values, nValues)` for a value type `T`.
pub type Get<T> = unsafe extern "C" fn(fmi3Instance, *const fmi3ValueReference, usize, *mut T, usize) -> fmi3Status;
/// `fmi3Set<Type>(instance, valueReferences, nValueReferences, values, nValues)` for a value type `T`.
pub type Set<T> = unsafe extern "C" fn(fmi3Instance, *const fmi3ValueReference, usize, *const T, usize) -> fmi3Status;
/// `fmi3GetBinary(instance, valueReferences, nValueReferences, valueSizes, values, nValues)`.
pub type GetBinary =
    unsafe extern "C" fn(fmi3Instance, *const fmi3ValueReference, usize, *mut usize, *mut fmi3Binary, usize) -> fmi3Status;
/// `fmi3SetBinary(instance, valueReferences, nValueReferences, valueSizes, values, nValues)`.
pub type SetBinary =
    unsafe extern "C" fn(fmi3Instance, *const fmi3ValueReference, usize, *const usize, *const fmi3Binary, usize) -> fmi3Status;
/// `fmi3GetClock(instance, valueReferences, nValueReferences, values)`.
pub type GetClock = unsafe extern "C" fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Clock) -> fmi3Status;
/// `fmi3SetClock(instance, valueReferences, nValueReferences, values)`.
pub type SetClock = unsafe extern "C" fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Clock) -> fmi3Status;
/// `fmi3GetNumberOfVariableDependencies(instance, valueReference, &nDependencies)`.
pub type GetNumberOfVariableDependencies = unsafe extern "C" fn(fmi3Instance, fmi3ValueReference, *mut usize) -> fmi3Status;
/// `fmi3GetVariableDependencies(instance, dependent, elementIndicesOfDependent,
/// independents, elementIndicesOfIndependents, dependencyKinds, nDependencies)`.
pub type GetVariableDependencies = unsafe extern "C" fn(
    fmi3Instance,
    fmi3ValueReference,
    *mut usize,
    *mut fmi3ValueReference,
    *mut usize,
    *mut fmi3DependencyKind,
    usize,
) -> fmi3Status;
/// `fmi3GetFMUState(instance, &state)`.
pub type GetFMUState = unsafe extern "C" fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
/// `fmi3SetFMUState(instance, state)`.
pub type SetFMUState = unsafe extern "C" fn(fmi3Instance, fmi3FMUState) -> fmi3Status;
/// `fmi3FreeFMUState(instance, &state)`.
pub type FreeFMUState = unsafe extern "C" fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
/// `fmi3SerializedFMUStateSize(instance, state, &size)`.
pub type SerializedFMUStateSize = unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status;
/// `fmi3SerializeFMUState(instance, state, serializedState, size)`.
pub type SerializeFMUState = unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut fmi3Byte, usize) -> fmi3Status;
/// `fmi3DeserializeFMUState(instance, serializedState, size, &state)`.
pub type DeserializeFMUState = unsafe extern "C" fn(fmi3Instance, *const fmi3Byte, usize, *mut fmi3FMUState) -> fmi3Status;
/// `fmi3GetDirectionalDerivative` and `fmi3GetAdjointDerivative(instance, unknowns,
/// nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity)`.
pub type GetDerivative = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3ValueReference,
    usize,
    *const fmi3Float64,
    usize,
    *mut fmi3Float64,
    usize,
) -> fmi3Status;
/// `fmi3GetIntervalDecimal(instance, valueReferences, nValueReferences, intervals, qualifiers)`.
pub type GetIntervalDecimal =
    unsafe extern "C" fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3Float64, *mut fmi3IntervalQualifier) -> fmi3Status;
/// `fmi3GetIntervalFraction(instance, valueReferences, nValueReferences, counters, resolutions, qualifiers)`.
pub type GetIntervalFraction = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut fmi3UInt64,
    *mut fmi3UInt64,
    *mut fmi3IntervalQualifier,
) -> fmi3Status;
/// `fmi3GetShiftFraction(instance, valueReferences, nValueReferences, counters, resolutions)`.
pub type GetShiftFraction =
    unsafe extern "C" fn(fmi3Instance, *const fmi3ValueReference, usize, *mut fmi3UInt64, *mut fmi3UInt64) -> fmi3Status;
/// `fmi3SetIntervalFraction` and `fmi3SetShiftFraction(instance, valueReferences, nValueReferences, counters, resolutions)`.
pub type SetFraction =
    unsafe extern "C" fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3UInt64, *const fmi3UInt64) -> fmi3Status;
/// `fmi3UpdateDiscreteStates(instance, &discreteStatesNeedUpdate, &terminateSimulation,
/// &nominalsOfContinuousStatesChanged, &valuesOfContinuousStatesChanged,
/// &nextEventTimeDefined, &nextEventTime)`.
pub type UpdateDiscreteStates = unsafe extern "C" fn(
    fmi3Instance,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
) -> fmi3Status;
/// `fmi3SetTime(instance, time)`.
pub type SetTime = unsafe extern "C" fn(fmi3Instance, fmi3Float64) -> fmi3Status;
/// `fmi3SetContinuousStates(instance, continuousStates, nContinuousStates)`.
pub type SetRealVector = unsafe extern "C" fn(fmi3Instance, *const fmi3Float64, usize) -> fmi3Status;
/// `fmi3GetContinuousStateDerivatives`, `fmi3GetEventIndicators`, `fmi3GetContinuousStates`,
/// `fmi3GetNominalsOfContinuousStates(instance, values, nValues)`.
pub type GetRealVector = unsafe extern "C" fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
/// `fmi3GetNumberOfEventIndicators` and `fmi3GetNumberOfContinuousStates(instance, &n)`.
pub type GetNumber = unsafe extern "C" fn(fmi3Instance, *mut usize) -> fmi3Status;
/// `fmi3CompletedIntegratorStep(instance, noSetFMUStatePriorToCurrentPoint,
/// &enterEventMode, &terminateSimulation)`.
pub type CompletedIntegratorStep = unsafe extern "C" fn(fmi3Instance, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean) -> fmi3Status;
/// `fmi3GetOutputDerivatives(instance, valueReferences, nValueReferences, orders, values, nValues)`.
pub type GetOutputDerivatives =
    unsafe extern "C" fn(fmi3Instance, *const fmi3ValueReference, usize, *const fmi3Int32, *mut fmi3Float64, usize) -> fmi3Status;
/// `fmi3DoStep(instance, currentCommunicationPoint, communicationStepSize,
/// noSetFMUStatePriorToCurrentPoint, &eventHandlingNeeded, &terminateSimulation,
/// &earlyReturn, &lastSuccessfulTime)`.
pub type DoStep = unsafe extern "C" fn(
    fmi3Instance,
    fmi3Float64,
    fmi3Float64,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
) -> fmi3Status;
