//! The one interface of a unit, whatever runs it: [`Unit`], an object-safe
//! trait in the spirit of libcosim's `slave` and proxy-fmu's `proxy_slave`.
//! Every backend implements it: FMI 2.0 co-simulation in this process
//! ([`super::local2::Local2`]), FMI 3.0 co-simulation in this process
//! ([`super::local3::Local3`]), a model-exchange FMU of either version
//! integrated by this master (`super::me::MeAdapter` over an FMI 2.0 or 3.0
//! model-exchange instance), and an isolated unit of any of these kinds in a
//! `cosim-host` child process ([`super::remote::Remote`], whose host serves
//! whichever `Unit` it instantiated). [`super::Instance`] owns one
//! `Box<dyn Unit>` and the context of its calls ([`Site`]); the algorithm
//! talks only to the `Instance`.
//!
//! The calls are those of FMI 2.0 co-simulation, typed as the master carries
//! values ([`super::md::VarType`]: Reals `f64`, Integers and Enumerations
//! `i32`, Booleans, Strings), with the FMI 3.0 types FMI 2.0 has not: 64-bit
//! integers (`i64` for `Int64` and `UInt32`, `u64` for `UInt64`) and bytes
//! (`Binary`); a backend of another interface maps them onto its own (FMI
//! 3.0: typed `fmi3Get/Set*`, each value converted exactly and range-checked
//! into the variable's type, the experiment passed to
//! `fmi3EnterInitializationMode`, input derivatives answered by intermediate
//! update; model exchange: an integration over the step). An FMI 2.0 backend
//! refuses the FMI 3.0-only calls (no FMI 2.0 variable has those types).
//! Every call names its variables by [`VarRef`]: the FMU's own value
//! reference and, for an element of an FMI 3.0 array, its offset (an FMI 2.0
//! backend refuses elements; the FMI 3.0 one makes whole-array calls of them).
//!
//! An FMI 3.0 co-simulation unit may be asked for event mode and early
//! return ([`StepOptions`], the scenario's `event_mode` and `early_return`):
//! its `do_step` then also handles the events the FMU reports (event mode,
//! the event iteration, back to step mode, all inside the one call, so that
//! between calls the unit is always in step mode), and
//! [`Unit::early_return`] says where the FMU stopped when it returned early.
//!
//! Architecture invariant: declarations only; no FMU call and no `unsafe` here.

#![deny(unsafe_code)]

use super::instance::{CallError, CallStats, LogMessage};
use super::md::VarRef;

/// How an FMI 3.0 co-simulation unit is instantiated beyond the defaults
/// (both off unless the scenario asks: `[[unit]] event_mode`, `early_return`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct StepOptions {
    /// `eventModeUsed = true`: after a step that reports `eventHandlingNeeded`
    /// (and after initialization) the unit goes through event mode,
    /// `fmi3UpdateDiscreteStates` until no update is needed, and back to step mode.
    pub event_mode: bool,
    /// `earlyReturnAllowed = true`: the FMU may end a step before its end
    /// (at an event); the master makes that time a communication point.
    pub early_return: bool,
}

/// What each call needs of the [`super::Instance`] that owns the unit: its
/// name and the communication time (for errors), and the call counts and
/// times the call adds to (the names it records are the FMI functions it made;
/// an isolated unit's are the requests and their round trips).
pub struct Site<'a> {
    /// The instance name from the scenario.
    pub name: &'a str,
    /// The communication time of the call, s.
    pub time: f64,
    /// Where the call is counted.
    pub stats: &'a mut CallStats,
}

/// One unit, in this process or in a host process. Calls come in the order of
/// the FMI 2.0 co-simulation state machine (the algorithm drives it); every
/// failed call is a [`CallError`] naming the unit, the call and the time.
pub trait Unit: Send {
    /// `fmi2SetupExperiment`: the relative `tolerance` if the unit should use
    /// one, the `start` and optional `stop` time, s.
    fn setup_experiment(&mut self, s: &mut Site, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<(), CallError>;
    /// `fmi2EnterInitializationMode`.
    fn enter_initialization_mode(&mut self, s: &mut Site) -> Result<(), CallError>;
    /// `fmi2ExitInitializationMode` (for model exchange also the initial event
    /// iteration and continuous-time mode).
    fn exit_initialization_mode(&mut self, s: &mut Site) -> Result<(), CallError>;
    /// `fmi2Terminate`.
    fn terminate(&mut self, s: &mut Site) -> Result<(), CallError>;

    /// `fmi2GetReal` of `vrs` into `out` (same length).
    fn get_real(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [f64]) -> Result<(), CallError>;
    /// `fmi2GetInteger` (Integers and Enumerations).
    fn get_integer(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [i32]) -> Result<(), CallError>;
    /// `fmi2GetBoolean`.
    fn get_boolean(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [bool]) -> Result<(), CallError>;
    /// `fmi2GetString`, copied out at once; a NULL string is empty.
    fn get_string(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [String]) -> Result<(), CallError>;
    /// `fmi2SetReal` of `vrs` to `values` (same length).
    fn set_real(&mut self, s: &mut Site, vrs: &[VarRef], values: &[f64]) -> Result<(), CallError>;
    /// `fmi2SetInteger`.
    fn set_integer(&mut self, s: &mut Site, vrs: &[VarRef], values: &[i32]) -> Result<(), CallError>;
    /// `fmi2SetBoolean`.
    fn set_boolean(&mut self, s: &mut Site, vrs: &[VarRef], values: &[bool]) -> Result<(), CallError>;
    /// `fmi2SetString` (NUL characters removed).
    fn set_string(&mut self, s: &mut Site, vrs: &[VarRef], values: &[&str]) -> Result<(), CallError>;

    /// `fmi3GetInt64` / `fmi3GetUInt32` (an FMI 3.0 `Int64` or `UInt32`, or an
    /// Enumeration with items beyond `i32`, as `i64`).
    fn get_int64(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [i64]) -> Result<(), CallError>;
    /// `fmi3GetUInt64`.
    fn get_uint64(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [u64]) -> Result<(), CallError>;
    /// `fmi3GetBinary`, the bytes copied out at once.
    fn get_binary(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [Vec<u8>]) -> Result<(), CallError>;
    /// `fmi3SetInt64` / `fmi3SetUInt32` (a value outside a `UInt32` is an error).
    fn set_int64(&mut self, s: &mut Site, vrs: &[VarRef], values: &[i64]) -> Result<(), CallError>;
    /// `fmi3SetUInt64`.
    fn set_uint64(&mut self, s: &mut Site, vrs: &[VarRef], values: &[u64]) -> Result<(), CallError>;
    /// `fmi3SetBinary`.
    fn set_binary(&mut self, s: &mut Site, vrs: &[VarRef], values: &[&[u8]]) -> Result<(), CallError>;

    /// `fmi2SetRealInputDerivatives`: derivative `orders[i]` of input `vrs[i]` for the next step.
    fn set_real_input_derivatives(&mut self, s: &mut Site, vrs: &[VarRef], orders: &[i32], values: &[f64]) -> Result<(), CallError>;
    /// `fmi2GetDirectionalDerivative`: `out = J[unknowns, knowns] * seed`.
    fn directional_derivative(&mut self, s: &mut Site, unknowns: &[VarRef], knowns: &[VarRef], seed: &[f64], out: &mut [f64]) -> Result<(), CallError>;

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = false)`.
    fn do_step(&mut self, s: &mut Site, t: f64, h: f64) -> Result<(), CallError>;
    /// After a discarded step: did the unit ask to end the simulation (`fmi2Terminated`)?
    fn terminated(&mut self, s: &mut Site) -> bool;
    /// After a successful [`Unit::do_step`]: the time the unit stopped at when it
    /// returned early (FMI 3.0 `earlyReturn`, its `lastSuccessfulTime`; it is then
    /// at that time, events handled), `None` when it did not. Only a unit
    /// instantiated with [`StepOptions::early_return`] returns early; no FMU call.
    fn early_return(&self) -> Option<f64> {
        None
    }

    /// Save the state into `slot` (`fmi2GetFMUstate`; a slot's state is reused).
    fn save_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError>;
    /// Restore the state saved in `slot` (`fmi2SetFMUstate`).
    fn restore_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError>;
    /// Free the states saved so far (`fmi2FreeFMUstate`); also done when the unit is dropped.
    fn free_states(&mut self);

    /// Whether it can save and restore its state (declared and, in this process, exported).
    fn can_roll_back(&self) -> bool;
    /// The messages it logged since the last call of this function.
    fn take_recent(&self) -> Vec<LogMessage>;
    /// The integrator's counters of a model-exchange unit in this process.
    fn me_stats(&self) -> Option<crate::me::Stats> {
        None
    }
    /// The host process id of an isolated unit.
    fn host_pid(&self) -> Option<u32> {
        None
    }
}
