//! The typed getter and setter bodies both FMI versions share: one body for
//! every `fmi2Get*`/`fmi3Get*` of a numeric or boolean type, one for the
//! string getters, one for every setter. A version's function passes what
//! differs: the type it asks for ([`Want`]: an FMI 2.0 base type or an FMI
//! 3.0 type, which also says which version's value references, messages and
//! parameter names apply), the array sizes (FMI 3.0 passes `nValues`), and
//! how a C value becomes a stored one and back. Each element is checked in a
//! first pass over the caller's arrays and read or written in a second, so
//! that a call keeps no copy of them and allocates nothing (string getters
//! and setters aside: they copy the strings).
//!
//! Must never: dereference a caller's pointer before its null check
//! ([`super::slice`]), write a value before every element of the call was
//! accepted, or let a unit see a raw pointer.

use super::*;
use crate::spec::VarSpec;
/// The FMI 3.0 variable types, naming what a getter or setter asks for.
pub use fmi_schema::fmi3::VarType as Type3;

/// What a value reference names: a variable of the unit, or FMI 3.0's `time`.
#[derive(Copy, Clone, Debug)]
pub enum Target {
    /// The unit's variable.
    Var(Vr),
    /// The independent variable (FMI 3.0 only).
    Time,
}

/// The type a getter or setter asks for, in its version's terms.
#[derive(Copy, Clone, Debug)]
pub enum Want {
    /// An FMI 2.0 base type (`fmi2GetReal`: `Real`).
    Fmi2(VarType),
    /// An FMI 3.0 type (`fmi3GetFloat64`: `Float64`).
    Fmi3(Type3),
}

impl Want {
    /// The version whose functions ask for this.
    pub fn api(self) -> Api {
        match self {
            Want::Fmi2(_) => Api::Fmi2,
            Want::Fmi3(_) => Api::Fmi3,
        }
    }

    /// The C parameter names of the value-reference and value arrays.
    fn array_names(self) -> (&'static str, &'static str) {
        match self {
            Want::Fmi2(_) => ("vr", "value"),
            Want::Fmi3(_) => ("valueReferences", "values"),
        }
    }
}

/// The FMI 3.0 type of a unit's variable.
pub(crate) fn type3(t: VarType) -> Type3 {
    match t {
        VarType::Real => Type3::Float64,
        VarType::Integer => Type3::Int32,
        VarType::Boolean => Type3::Boolean,
        VarType::String => Type3::String,
        VarType::Enumeration => Type3::Enumeration,
    }
}

/// `nValues` must equal `nValueReferences`: every variable is a scalar.
pub(crate) fn scalar_sizes(n_vr: usize, n_values: usize) -> Result<(), String> {
    if n_values != n_vr {
        return Err(format!("nValues = {n_values} for {n_vr} value references: every variable of this FMU is a scalar"));
    }
    Ok(())
}

impl<U: Unit> Instance<U> {
    /// Value reference `vr` as a variable of FMI 3.0 type `want` (or `time`).
    #[inline]
    fn check3(&self, vr: u32, want: Type3) -> Result<Target, String> {
        if vr == self.exported.time_vr {
            return match want {
                Type3::Float64 => Ok(Target::Time),
                _ => Err(format!("value reference {vr} is `time`, a Float64 variable, not {want}")),
            };
        }
        match self.exported.checks.get(vr as usize) {
            Some(c) if type3(c.ty) == want => Ok(Target::Var(Vr(vr))),
            _ => Err(self.wrong_var3(vr, want)),
        }
    }

    /// Why `vr` is not a variable of FMI 3.0 type `want`: the messages name the variable from its declaration.
    #[cold]
    #[inline(never)]
    fn wrong_var3(&self, vr: u32, want: Type3) -> String {
        match self.spec().var(Vr(vr)) {
            None => format!("unknown value reference {vr} (this FMU has 0..={})", self.exported.time_vr),
            Some(v) => format!("value reference {vr} is `{}`, a {} variable, not {want}", v.name, type3(v.var_type())),
        }
    }

    /// Value reference `vr` as a variable of type `want`.
    fn target(&self, vr: u32, want: Want) -> Result<Target, String> {
        match want {
            Want::Fmi2(t) => self.check_var(vr, t).map(Target::Var),
            Want::Fmi3(t) => self.check3(vr, t),
        }
    }

    /// Whether [`Instance::target`] accepts `vr` for `want`: the test made on
    /// every element of a getter, a few comparisons inlined into its loop
    /// (the message of a refusal is [`Instance::target`]'s, written only then).
    #[inline(always)]
    fn accepts(&self, vr: u32, want: Want) -> bool {
        let check = self.exported.checks.get(vr as usize);
        match want {
            Want::Fmi2(t) => matches!(check, Some(c) if c.ty == t),
            Want::Fmi3(t) => match check {
                Some(c) => type3(c.ty) == t,
                // the one reference after the unit's variables
                None => vr == self.exported.time_vr && t == Type3::Float64,
            },
        }
    }

    /// Whether [`Instance::settable_target`] accepts `vr` for `want`, as
    /// [`Instance::accepts`] for a setter (`time` is never settable).
    #[inline(always)]
    fn accepts_setting(&self, vr: u32, want: Want) -> bool {
        let Some(c) = self.exported.checks.get(vr as usize) else { return false };
        let type_ok = match want {
            Want::Fmi2(t) => c.ty == t,
            Want::Fmi3(t) => type3(c.ty) == t,
        };
        type_ok && c.may_be_set(self.now.mode)
    }

    /// Why [`Instance::target`] refuses `vr` (a refused element only).
    #[cold]
    #[inline(never)]
    fn target_refusal(&self, vr: u32, want: Want) -> String {
        self.target(vr, want).err().unwrap_or_else(|| format!("value reference {vr} refused"))
    }

    /// Why [`Instance::settable_target`] refuses `vr` (a refused element only).
    #[cold]
    #[inline(never)]
    fn setting_refusal(&self, vr: u32, want: Want) -> String {
        self.settable_target(vr, want).err().unwrap_or_else(|| format!("value reference {vr} refused"))
    }

    /// What a value reference that [`Instance::target`] accepted names
    /// (no check again: only FMI 3.0's `time` has the reference after the
    /// last variable, and an FMI 2.0 call never gets that far with it).
    #[inline(always)]
    fn accepted_target(&self, vr: u32) -> Target {
        if vr == self.exported.time_vr {
            Target::Time
        } else {
            Target::Var(Vr(vr))
        }
    }

    /// Value reference `vr` as a settable variable of type `want`.
    fn settable_target(&self, vr: u32, want: Want) -> Result<Vr, String> {
        match self.target(vr, want)? {
            Target::Time => Err("`time` is the independent variable and cannot be set".into()),
            Target::Var(r) => {
                self.check_settable(r)?;
                Ok(r)
            }
        }
    }

    /// The checks of every getter (state, sizes, each value reference, the
    /// value array), then outputs made current: the caller's value references,
    /// every one accepted (read them with [`Instance::accepted_target`]), and values.
    ///
    /// # Safety
    /// `vr` valid for `n_vr` elements, `values` for `n_values` (the FMI calling convention).
    #[inline]
    unsafe fn checked_get<'a, T>(
        &mut self,
        func: &str,
        want: Want,
        vr: *const u32,
        n_vr: usize,
        values: *mut T,
        n_values: usize,
    ) -> Result<(&'a [u32], &'a mut [T]), String> {
        self.require_mode(func, GET_MODES)?;
        scalar_sizes(n_vr, n_values)?;
        let (vr_name, values_name) = want.array_names();
        // SAFETY: per the FMI calling convention.
        let vrs = unsafe { slice(vr, n_vr, vr_name) }?;
        for &r in vrs {
            if !self.accepts(r, want) {
                return Err(self.target_refusal(r, want));
            }
        }
        // SAFETY: per the FMI calling convention.
        let out = unsafe { slice_mut(values, n_values, values_name) }?;
        if self.now.mode != Mode::Error {
            self.refresh_outputs().map_err(|e| e.to_string())?;
        }
        Ok((vrs, out))
    }
}

/// The modes a getter is allowed in.
const GET_MODES: &[Mode] = &[Mode::Initialization, Mode::StepComplete, Mode::Terminated, Mode::Error];
/// The modes a setter is allowed in (beside FMI 3.0 intermediate update mode for interpolated inputs).
const SET_MODES: &[Mode] = &[Mode::Instantiated, Mode::Initialization, Mode::StepComplete];

/// Every getter of a type other than String: `read` gives the value of each target.
///
/// # Safety
/// `vr` valid for `n_vr` elements, `values` for `n_values`.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn get_values<U: Unit, T>(
    c: *mut c_void,
    func: &'static str,
    want: Want,
    vr: *const u32,
    n_vr: usize,
    values: *mut T,
    n_values: usize,
    read: impl Fn(&Store, f64, Target) -> T,
) -> fmi2Status {
    with_instance::<U>(c, want.api(), func, |inst| {
        // SAFETY: per the FMI calling convention.
        let (vrs, out) = unsafe { inst.checked_get(func, want, vr, n_vr, values, n_values) }?;
        for (o, &r) in out.iter_mut().zip(vrs) {
            *o = read(&inst.now.store, inst.now.time, inst.accepted_target(r));
        }
        Ok(FMI2_OK)
    })
}

/// `fmi2GetString` and `fmi3GetString`: the strings stay valid until the next
/// string getter on this instance.
///
/// # Safety
/// `vr` valid for `n_vr` elements, `values` for `n_values`.
pub(crate) unsafe fn get_strings<U: Unit>(
    c: *mut c_void,
    func: &'static str,
    want: Want,
    vr: *const u32,
    n_vr: usize,
    values: *mut *const c_char,
    n_values: usize,
) -> fmi2Status {
    with_instance::<U>(c, want.api(), func, |inst| {
        // SAFETY: per the FMI calling convention.
        let (vrs, out) = unsafe { inst.checked_get(func, want, vr, n_vr, values, n_values) }?;
        let strings: Vec<CString> = vrs
            .iter()
            .map(|&r| match inst.accepted_target(r) {
                Target::Var(r) => CString::new(inst.now.store.string(r).replace('\0', "")).unwrap_or_default(),
                Target::Time => CString::default(),
            })
            .collect();
        inst.strings_out = strings;
        for (o, s) in out.iter_mut().zip(&inst.strings_out) {
            *o = s.as_ptr();
        }
        Ok(FMI2_OK)
    })
}

/// The value of a Real (FMI 3.0 Float64) target: a Real variable, or the time.
pub fn read_float64(s: &Store, time: f64, t: Target) -> f64 {
    match t {
        Target::Var(r) => s.real(r),
        Target::Time => time,
    }
}

/// The value of an Integer (FMI 3.0 Int32) target (only Float64 targets are ever `time`).
pub fn read_int32(s: &Store, _: f64, t: Target) -> i32 {
    match t {
        Target::Var(r) => s.integer(r),
        Target::Time => 0,
    }
}

/// The value of a Boolean target (only Float64 targets are ever `time`).
pub fn read_boolean(s: &Store, _: f64, t: Target) -> bool {
    match t {
        Target::Var(r) => s.boolean(r),
        Target::Time => false,
    }
}

/// An FMI 2.0 Boolean target as `fmi2Boolean` (a C int, 0 or 1).
pub fn read_boolean_int(s: &Store, time: f64, t: Target) -> c_int {
    read_boolean(s, time, t) as c_int
}

/// A getter of a type this FMU has no variables of: every value reference is refused before this is called.
pub fn read_none<T: Default>(_: &Store, _: f64, _: Target) -> T {
    T::default()
}

/// A value a setter accepted, as the store holds it.
#[derive(Clone, Debug)]
pub enum Value {
    /// A Real (from `fmi2SetReal`, `fmi3SetFloat64`).
    Real(f64),
    /// An Integer (from `fmi2SetInteger`, `fmi3SetInt32`).
    Integer(i32),
    /// A Boolean.
    Boolean(bool),
    /// A String.
    String(String),
}

/// Every setter: `value` checks and converts each element (with the variable
/// it goes to); nothing is written unless every element is accepted. `value`
/// is `unsafe` for the string converter, which reads the caller's pointer.
///
/// Two passes over the caller's arrays: the first checks every element (its
/// reference, its conversion, a Real's range), the second converts again and
/// writes. Converting twice costs a string setter a second copy of its
/// strings (parameters, set once); a numeric setter it spares a buffer of
/// converted values (a crank-train input set is 15 values).
///
/// # Safety
/// `vr` valid for `n_vr` elements, `values` for `n_values`.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn set_values<U: Unit, T: Copy>(
    c: *mut c_void,
    func: &'static str,
    want: Want,
    vr: *const u32,
    n_vr: usize,
    values: *const T,
    n_values: usize,
    value: unsafe fn(&VarSpec, T) -> Result<Value, String>,
) -> fmi2Status {
    with_instance::<U>(c, want.api(), func, |inst| {
        // Only an FMI 3.0 instance is ever in intermediate update mode (inside fmi3DoStep).
        let intermediate = inst.now.mode == Mode::IntermediateUpdate;
        if !intermediate {
            inst.require_mode(func, SET_MODES)?;
        }
        scalar_sizes(n_vr, n_values)?;
        let (vr_name, values_name) = want.array_names();
        // SAFETY: per the FMI calling convention.
        let (vrs, vals) = unsafe { (slice(vr, n_vr, vr_name)?, slice(values, n_values, values_name)?) };
        let spec = inst.spec();
        for (&r, &x) in vrs.iter().zip(vals) {
            if !inst.accepts_setting(r, want) {
                return Err(inst.setting_refusal(r, want));
            }
            let r = Vr(r);
            let var = &spec.variables[r.index()];
            if intermediate && !spec.interpolates(var) {
                return Err(format!("`{}` cannot be set in intermediate update mode (only inputs with intermediateUpdate=\"true\")", var.name));
            }
            // SAFETY: `x` is an element of the caller's array; a pointer element (a string)
            // is null or NUL-terminated by the FMI calling convention.
            if let Value::Real(x) = unsafe { value(var, x) }? {
                inst.check_real_value(r, x)?;
            }
        }
        // Every element accepted: each reference is a settable variable and converts.
        for (&r, &x) in vrs.iter().zip(vals) {
            let r = Vr(r);
            // SAFETY: as in the first pass (the same element).
            match unsafe { value(&spec.variables[r.index()], x) }? {
                Value::Real(x) => inst.now.store.set_real(r, x),
                Value::Integer(x) => inst.now.store.set_integer(r, x),
                Value::Boolean(x) => inst.now.store.set_boolean(r, x),
                Value::String(x) => inst.now.store.set_string(r, &x),
            }
            inst.mark_set(r);
        }
        Ok(FMI2_OK)
    })
}

/// A Real (FMI 3.0 Float64) value (checked finite and in range by the setter).
pub fn value_float64(_: &VarSpec, x: f64) -> Result<Value, String> {
    Ok(Value::Real(x))
}

/// An Integer (FMI 3.0 Int32) value.
pub fn value_int32(_: &VarSpec, x: i32) -> Result<Value, String> {
    Ok(Value::Integer(x))
}

/// A Boolean value from the caller's `fmi2Boolean` (a C int) or FMI 3.0 C
/// `bool` read as its byte: anything but zero is true.
pub fn value_boolean<B: Copy + PartialEq + Default>(_: &VarSpec, x: B) -> Result<Value, String> {
    Ok(Value::Boolean(x != B::default()))
}

/// A String value from the caller's pointer.
///
/// # Safety
/// `x` null or a NUL-terminated string.
pub unsafe fn value_string(v: &VarSpec, x: *const c_char) -> Result<Value, String> {
    // SAFETY: per the FMI calling convention, a non-null element is a NUL-terminated string.
    let s = unsafe { c_str(x) }.ok_or_else(|| format!("value for `{}` is a null pointer", v.name))?;
    Ok(Value::String(s))
}

/// A setter of a type this FMU has no variables of: every value reference is refused before this is called.
pub fn value_none<T>(v: &VarSpec, _: T) -> Result<Value, String> {
    Err(format!("`{}` is not of this type", v.name))
}
