//! The plain Rust side of a unit: the variable [`Store`], the [`Unit`] trait a
//! unit implements, and the context ([`Ctx`]) and errors it works with.
//!
//! Architecture invariant: no FFI types and no `unsafe` here. A unit written
//! against this module can be tested without any C ABI.

use crate::spec::{ModelSpec, Start, Vr};
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::path::PathBuf;

/// Current values of all variables of one instance, indexed by value
/// reference. Each typed vector has one slot per variable (slots of other
/// types are unused), so access is a plain index.
#[derive(Debug, Serialize, Deserialize)]
pub struct Store {
    reals: Vec<f64>,
    integers: Vec<i32>,
    booleans: Vec<bool>,
    strings: Vec<String>,
    /// Names the contents of `strings`: a number no other contents ever had
    /// in this process, drawn anew by every [`Store::set_string`], at
    /// [`Store::from_spec`] and on deserializing, and handed on by `clone`
    /// and `clone_from`. Two stores with the same number hold the same
    /// strings, so that an FMU state save (`clone_from`) skips the string
    /// slots when no string was set since the last save (the crank train has
    /// 495 slots, all but a few empty). Not serialized; not compared.
    #[serde(skip, default = "fresh_strings_id")]
    strings_id: u64,
    /// Input derivatives set by `fmi2SetRealInputDerivatives` for the next
    /// step: `input_derivatives[vr][k-1]` is the k-th time derivative.
    input_derivatives: Vec<[f64; MAX_INPUT_DERIVATIVE_ORDER]>,
}

/// Highest input derivative order a unit can receive.
pub const MAX_INPUT_DERIVATIVE_ORDER: usize = 3;

/// A number for [`Store::strings_id`] that no store's strings had before.
fn fresh_strings_id() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// Every value slot and input derivative (not [`Store::strings_id`], which only names contents).
impl PartialEq for Store {
    fn eq(&self, other: &Self) -> bool {
        self.reals == other.reals
            && self.integers == other.integers
            && self.booleans == other.booleans
            && self.strings == other.strings
            && self.input_derivatives == other.input_derivatives
    }
}

impl Clone for Store {
    fn clone(&self) -> Self {
        Store {
            reals: self.reals.clone(),
            integers: self.integers.clone(),
            booleans: self.booleans.clone(),
            strings: self.strings.clone(),
            strings_id: self.strings_id,
            input_derivatives: self.input_derivatives.clone(),
        }
    }

    /// Reuses the buffers (FMU states are overwritten every step).
    fn clone_from(&mut self, src: &Self) {
        self.reals.clone_from(&src.reals);
        self.integers.clone_from(&src.integers);
        self.booleans.clone_from(&src.booleans);
        self.input_derivatives.clone_from(&src.input_derivatives);
        if self.strings_id == src.strings_id {
            // the same contents (see `strings_id`): nothing to copy
            return;
        }
        self.strings_id = src.strings_id;
        // Most slots of `strings` belong to variables of other types and are
        // empty: comparing first skips a call per slot (the crank train's 495).
        if self.strings.len() == src.strings.len() {
            for (d, s) in self.strings.iter_mut().zip(&src.strings) {
                if !(d.is_empty() && s.is_empty()) {
                    d.clone_from(s);
                }
            }
        } else {
            self.strings.clone_from(&src.strings);
        }
    }
}

impl Store {
    /// A store holding the declared start values (zero / false / empty where none).
    pub fn from_spec(spec: &ModelSpec) -> Self {
        let n = spec.variables.len();
        let mut s = Store {
            reals: vec![0.0; n],
            integers: vec![0; n],
            booleans: vec![false; n],
            strings: vec![String::new(); n],
            strings_id: fresh_strings_id(),
            input_derivatives: vec![[0.0; MAX_INPUT_DERIVATIVE_ORDER]; n],
        };
        for (i, v) in spec.variables.iter().enumerate() {
            match &v.start {
                Start::Real(x) => s.reals[i] = x.unwrap_or(0.0),
                Start::Integer(x) => s.integers[i] = x.unwrap_or(0),
                Start::Boolean(x) => s.booleans[i] = x.unwrap_or(false),
                Start::String(x) => s.strings[i] = x.clone().unwrap_or_default(),
            }
        }
        s
    }

    /// Lengths of the typed vectors (used to check a deserialized state fits).
    pub fn shape(&self) -> [usize; 5] {
        [self.reals.len(), self.integers.len(), self.booleans.len(), self.strings.len(), self.input_derivatives.len()]
    }

    /// Value of Real variable `vr`.
    pub fn real(&self, vr: Vr) -> f64 {
        self.reals[vr.index()]
    }
    /// Set Real variable `vr` (an input or parameter the master set, or an output the unit computed).
    pub fn set_real(&mut self, vr: Vr, value: f64) {
        self.reals[vr.index()] = value;
    }
    /// Value of Integer variable `vr`.
    pub fn integer(&self, vr: Vr) -> i32 {
        self.integers[vr.index()]
    }
    /// Set Integer variable `vr`.
    pub fn set_integer(&mut self, vr: Vr, value: i32) {
        self.integers[vr.index()] = value;
    }
    /// Value of Boolean variable `vr`.
    pub fn boolean(&self, vr: Vr) -> bool {
        self.booleans[vr.index()]
    }
    /// Set Boolean variable `vr`.
    pub fn set_boolean(&mut self, vr: Vr, value: bool) {
        self.booleans[vr.index()] = value;
    }
    /// Value of String variable `vr`.
    pub fn string(&self, vr: Vr) -> &str {
        &self.strings[vr.index()]
    }
    /// Set String variable `vr`.
    pub fn set_string(&mut self, vr: Vr, value: &str) {
        self.strings[vr.index()] = value.to_string();
        self.strings_id = fresh_strings_id();
    }

    /// The `order`-th time derivative of input `vr` (1 ..= 3) for this step; 0 if not set.
    pub fn input_derivative(&self, vr: Vr, order: usize) -> f64 {
        self.input_derivatives[vr.index()][order - 1]
    }
    /// Set the `order`-th time derivative (1 ..= 3) of input `vr` for the next step (`fmi2SetRealInputDerivatives`).
    pub fn set_input_derivative(&mut self, vr: Vr, order: usize, value: f64) {
        self.input_derivatives[vr.index()][order - 1] = value;
    }
    /// Forget all input derivatives (done after every step: they apply to one step only).
    pub fn clear_input_derivatives(&mut self) {
        for d in &mut self.input_derivatives {
            *d = [0.0; MAX_INPUT_DERIVATIVE_ORDER];
        }
    }
    /// Forget the input derivatives of `vrs`, the variables that can have
    /// any: what the FMI shell does after every step, over the Real inputs
    /// (the only variables `fmi2SetRealInputDerivatives` and FMI 3.0's
    /// intermediate update accept) instead of every slot (the crank train:
    /// 495 slots, 12 kB, for a few dozen inputs).
    pub fn clear_input_derivatives_of(&mut self, vrs: &[Vr]) {
        for &vr in vrs {
            self.input_derivatives[vr.index()] = [0.0; MAX_INPUT_DERIVATIVE_ORDER];
        }
    }
    /// Input `vr` at `dt` after the step start: the Taylor polynomial of the
    /// input value and the derivatives the master passed (constant if none).
    pub fn input_at(&self, vr: Vr, dt: f64) -> f64 {
        let d = &self.input_derivatives[vr.index()];
        self.reals[vr.index()] + dt * (d[0] + dt / 2.0 * (d[1] + dt / 3.0 * d[2]))
    }
    /// Whether any derivative was passed for input `vr`.
    pub fn has_input_derivatives(&self, vr: Vr) -> bool {
        self.input_derivatives[vr.index()].iter().any(|&d| d != 0.0)
    }
}

/// Severity of a message a unit logs.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum LogLevel {
    /// Informative; forwarded with `fmi2OK`.
    Info,
    /// Something is doubtful but the call succeeded; forwarded with `fmi2Warning`.
    Warning,
    /// The call failed; forwarded with `fmi2Error`.
    Error,
}

/// What a unit gets besides its variables: where it runs, and a place to log.
#[derive(Debug, Default)]
pub struct Ctx {
    /// The instance name the master gave.
    pub instance_name: String,
    /// The FMU's `resources/` folder, when the master passed one.
    pub resource_dir: Option<PathBuf>,
    /// The tolerance from `fmi2SetupExperiment`, when defined.
    pub tolerance: Option<f64>,
    /// Start time from `fmi2SetupExperiment`.
    pub start_time: f64,
    messages: Vec<(LogLevel, String)>,
}

impl Ctx {
    /// A context for instance `instance_name`, without resources, tolerance or messages, at time 0.
    pub fn new(instance_name: &str) -> Self {
        Ctx { instance_name: instance_name.to_string(), ..Default::default() }
    }
    /// Log an informative message (forwarded to the master's logger after the call).
    pub fn info(&mut self, message: impl Into<String>) {
        self.messages.push((LogLevel::Info, message.into()));
    }
    /// Log a warning; the call still returns `fmi2Warning` instead of `fmi2OK`.
    pub fn warn(&mut self, message: impl Into<String>) {
        self.messages.push((LogLevel::Warning, message.into()));
    }
    /// Take the messages logged so far.
    pub fn take_messages(&mut self) -> Vec<(LogLevel, String)> {
        std::mem::take(&mut self.messages)
    }
    /// Whether anything was logged since the messages were last taken (the
    /// shell's test before forwarding, made on every call).
    #[inline]
    pub fn has_messages(&self) -> bool {
        !self.messages.is_empty()
    }
    /// Resolve a file parameter: absolute paths as they are, relative paths
    /// against the resource folder when there is one, else the working directory.
    pub fn resolve_path(&self, file: &str) -> PathBuf {
        let p = PathBuf::from(file);
        if p.is_absolute() {
            return p;
        }
        match &self.resource_dir {
            Some(dir) if dir.join(&p).exists() => dir.join(p),
            _ => p,
        }
    }
}

/// Why a unit call failed. Each variant names what is at fault.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum UnitError {
    /// A parameter value is refused (non-physical, out of range).
    #[error("parameter `{name}` = {value}: {reason}")]
    Parameter {
        /// The parameter's variable name.
        name: String,
        /// The value it was given, as text.
        value: String,
        /// Why it is refused (the admissible range or the violated condition).
        reason: String,
    },
    /// An input file (table) is refused at `line`.
    #[error("{file}{}: {reason}", if *line > 0 { format!(":{line}") } else { String::new() })]
    File {
        /// The file as the parameter named it.
        file: String,
        /// Line of the offending row, 1-based (0: the file as a whole).
        line: usize,
        /// What is wrong there.
        reason: String,
    },
    /// A computed value is not finite.
    #[error("`{name}` is not finite ({value}) at t = {time} s")]
    NonFinite {
        /// The output or state that is not finite.
        name: String,
        /// Its value (NaN or an infinity).
        value: f64,
        /// Simulation time, s.
        time: f64,
    },
    /// The unit does not provide this function.
    #[error("{0} is not provided by this unit")]
    NotProvided(&'static str),
    /// Any other failure, with its explanation.
    #[error("{0}")]
    Other(String),
}

impl UnitError {
    /// A refused parameter.
    pub fn parameter(name: &str, value: impl ToString, reason: &str) -> Self {
        UnitError::Parameter { name: name.to_string(), value: value.to_string(), reason: reason.to_string() }
    }
}

/// How a step ended, when it did not fail.
#[derive(Clone, Debug, PartialEq)]
pub enum StepOutcome {
    /// The step was taken; outputs are at the step end.
    Completed,
    /// The step was taken (the state is at the step end) but the outputs were
    /// not written: the shell calls [`Unit::compute_outputs`] when they are
    /// next read, with the inputs current then. For units whose outputs are
    /// algebraic in the inputs (films, contacts): the master sets the new
    /// inputs at the step end before reading, so evaluating in `do_step` too
    /// would be wasted work (the ring's thermal loop is 170 us an evaluation).
    CompletedOutputsPending,
    /// The unit cannot take a step this large (`fmi2Discard`); the master
    /// should retry with a smaller one after restoring a saved state.
    Discard(String),
    /// The unit asks the simulation to stop (`fmi2Discard` with the
    /// `fmi2Terminated` status true); outputs are valid at the step end.
    Terminate(String),
}

/// What a co-simulation unit implements. The FMI shell (see [`crate::export_fmu!`])
/// owns a `Store` and an `Option<Self>` and calls these in the order the FMI 2.0
/// state machine allows.
///
/// FMU state (get/set/serialize) is a clone / postcard serialization of the
/// unit together with its store: everything the unit needs to continue
/// bit-identically must live in `Self`.
pub trait Unit: Sized + Clone + Send + Serialize + DeserializeOwned + 'static {
    /// The single declaration of the unit's variables and capabilities.
    fn spec() -> ModelSpec;

    /// Build the unit from the parameter and input start values in `store`.
    /// Called on entering initialization mode and again when a parameter is
    /// set during initialization. Refuse non-physical parameters with
    /// [`UnitError::Parameter`].
    fn new(store: &Store, ctx: &mut Ctx) -> Result<Self, UnitError>;

    /// Write the outputs at `time` into `store` from the unit's state and the
    /// current inputs. Must not advance the state (it may update caches).
    fn compute_outputs(&mut self, time: f64, store: &mut Store, ctx: &mut Ctx) -> Result<(), UnitError>;

    /// Advance from `time` to `time + h`. Inputs are the values in `store` at
    /// `time` together with the input derivatives (use [`Store::input_at`]).
    /// On `Completed`, the outputs at `time + h` must be in `store`.
    fn do_step(&mut self, time: f64, h: f64, store: &mut Store, ctx: &mut Ctx) -> Result<StepOutcome, UnitError>;

    /// `fmi2GetDirectionalDerivative`: `out[i] = sum_j d unknowns[i] / d knowns[j] * seed[j]`
    /// at the current point. Units that declare `provides_directional_derivative` implement it.
    fn directional_derivative(
        &mut self,
        _time: f64,
        _store: &mut Store,
        _unknowns: &[Vr],
        _knowns: &[Vr],
        _seed: &[f64],
        _out: &mut [f64],
        _ctx: &mut Ctx,
    ) -> Result<(), UnitError> {
        Err(UnitError::NotProvided("fmi2GetDirectionalDerivative"))
    }

    /// `fmi2GetRealOutputDerivatives`: the `order`-th time derivative of output `vr`.
    fn output_derivative(&self, _store: &Store, _vr: Vr, _order: u32) -> Result<f64, UnitError> {
        Err(UnitError::NotProvided("fmi2GetRealOutputDerivatives"))
    }

    /// A tunable parameter changed between steps (default: rebuild nothing).
    fn tunable_changed(&mut self, _store: &Store, _ctx: &mut Ctx) -> Result<(), UnitError> {
        Ok(())
    }
}

/// The seed of `fmi2GetDirectionalDerivative` as a direction in a unit's
/// input vector: `du[i] = sum of seed[j]` over the knowns equal to `inputs[i]`.
/// A known that is not in `inputs` is an error naming its value reference.
pub fn seed_on_inputs<const N: usize>(inputs: &[Vr; N], knowns: &[Vr], seed: &[f64]) -> Result<[f64; N], UnitError> {
    let mut du = [0.0; N];
    for (j, &k) in knowns.iter().enumerate() {
        let i = inputs
            .iter()
            .position(|&v| v == k)
            .ok_or_else(|| UnitError::Other(format!("directional derivative: value reference {} is not an input", k.0)))?;
        du[i] += seed[j];
    }
    Ok(du)
}

/// Central finite-difference directional derivative of outputs that depend
/// directly on inputs (a helper for units whose outputs are a function of
/// their inputs, e.g. force elements). Evaluates `compute_outputs` at
/// `inputs +/- step * seed`, with a relative step per known.
pub fn finite_difference_directional_derivative<U: Unit>(
    unit: &mut U,
    time: f64,
    store: &mut Store,
    unknowns: &[Vr],
    knowns: &[Vr],
    seed: &[f64],
    out: &mut [f64],
    ctx: &mut Ctx,
) -> Result<(), UnitError> {
    let base: Vec<f64> = knowns.iter().map(|&k| store.real(k)).collect();
    // Step along the seed direction, scaled to the knowns' magnitude.
    let scale = knowns
        .iter()
        .zip(seed)
        .map(|(&k, &s)| (store.real(k).abs().max(1e-8)) * s.abs())
        .fold(0.0_f64, f64::max)
        .max(1e-12);
    let norm = seed.iter().map(|s| s.abs()).fold(0.0_f64, f64::max).max(1e-300);
    let eps = 1e-6 * scale / norm;
    let mut eval = |sign: f64, store: &mut Store| -> Result<Vec<f64>, UnitError> {
        for (j, &k) in knowns.iter().enumerate() {
            store.set_real(k, base[j] + sign * eps * seed[j]);
        }
        unit.compute_outputs(time, store, ctx)?;
        Ok(unknowns.iter().map(|&u| store.real(u)).collect())
    };
    let plus = eval(1.0, store)?;
    let minus = eval(-1.0, store)?;
    for (j, &k) in knowns.iter().enumerate() {
        store.set_real(k, base[j]);
    }
    unit.compute_outputs(time, store, ctx)?;
    for i in 0..unknowns.len() {
        out[i] = (plus[i] - minus[i]) / (2.0 * eps);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{ModelSpec, Vr};
    use crate::{declare_variables, real, string};

    declare_variables! {
        fn variables;
        NAME = string("name").parameter().start_str("first");
        NOTE = string("note").parameter().start_str("");
        X = real("x").input().start(1.5);
        Y = real("y").output();
    }

    fn store() -> Store {
        Store::from_spec(&ModelSpec::new("s", "s", "store test", variables()))
    }

    /// `clone_from` (the FMU state save into an existing state) skips the
    /// string slots empty on both sides; every other slot must be copied, in
    /// both directions: a string set only in the source, one set only in the
    /// destination, one set in both, and the numbers and input derivatives.
    /// Expected: the destination equals the source (`PartialEq` of every slot).
    /// Caught: a skip condition that also skips a slot empty on one side only.
    #[test]
    fn clone_from_copies_every_slot_whatever_the_destination_held() {
        let mut src = store();
        src.set_string(NOTE, "set in the source only");
        src.set_real(Y, -2.0);
        src.set_input_derivative(X, 2, 4.0);
        let mut dst = store();
        dst.set_string(NAME, "");
        dst.set_string(Vr(2), "a stale string in a Real's slot");
        dst.set_real(X, 9.0);
        dst.clone_from(&src);
        assert_eq!(dst, src);
        assert_eq!((dst.string(NAME), dst.string(NOTE), dst.string(Vr(2))), ("first", "set in the source only", ""));
        // and back: the destination's own strings overwritten by the source's empty ones
        let mut back = src.clone();
        back.clone_from(&store());
        assert_eq!(back, store());
    }

    /// The save skips the string slots when both stores hold the same strings
    /// (`strings_id`): a string set on either side since the last save or
    /// restore, and a store read back from bytes, must still be copied. The
    /// pattern of an FMU state: saved once (`clone`), then saved into and
    /// restored from (`clone_from`). Expected: the strings last set, each time.
    /// Caught: `set_string` not drawing a new id (the save after the live
    /// store's string changed kept the old string), and deserialized stores
    /// all given the same id (`#[serde(skip)]` alone: 0 for every one).
    #[test]
    fn a_string_set_since_the_last_save_is_copied_by_the_next() {
        let mut live = store();
        let mut saved = live.clone();
        live.set_string(NOTE, "set after the first save");
        saved.clone_from(&live);
        assert_eq!(saved.string(NOTE), "set after the first save");
        // restoring over a live string set since the save
        live.set_string(NAME, "set after the second save");
        live.clone_from(&saved);
        assert_eq!((live.string(NAME), live.string(NOTE)), ("first", "set after the first save"));
        assert_eq!(live, saved);
        // the same strings on both sides: the skip leaves them as they are
        saved.clone_from(&live);
        assert_eq!(saved, live);
        // two stores read back from bytes of different strings: each its own contents
        let first: Store = postcard::from_bytes(&postcard::to_stdvec(&live).unwrap()).unwrap();
        assert_eq!(first, live);
        live.set_string(NOTE, "changed after writing");
        let mut second: Store = postcard::from_bytes(&postcard::to_stdvec(&live).unwrap()).unwrap();
        second.clone_from(&first);
        assert_eq!(second.string(NOTE), "set after the first save");
    }
}
