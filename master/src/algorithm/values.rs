//! Values of every type between the units: a unit's outputs are read and its
//! connected inputs set with the `fmi2Get*`/`fmi2Set*` (FMI 3.0: `fmi3Get*`/
//! `fmi3Set*`) function of each carrier ([`crate::system::ByType`]). The
//! master keeps every value as an `f64` (Integers and Enumerations exactly,
//! Booleans as 0/1, 64-bit integers rounded, Strings and bytes 0), so history,
//! propagation, observers and rollback treat them alike; the values an `f64`
//! cannot carry live beside it, exactly ([`Exact`]: Strings, `Int64`/`UInt32`
//! as `i64`, `UInt64`, `Binary`; `Master::exact`, by output index), and are
//! restored on rollback from the last accepted point. An input is set from
//! its source's exact value, widened where the connection widens (`Int32`
//! -> `Int64`, `UInt32` -> `UInt64`, ...: `crate::system` admits only
//! widenings, so each conversion here is exact). A unit whose values are all
//! Real makes exactly one `fmi2GetReal`/`fmi2SetReal` of all of them, as
//! before there were other types.
//!
//! Discrete signals (every non-Real, and Reals that are not `continuous`) are
//! held over a step: they are set at the communication points only (by the
//! propagation) and never extrapolated ([`super::step`]) nor counted in the
//! error estimate ([`super::error`]).
//!
//! Architecture invariant: moves values only; never decides anything.

use super::{Failure, Master, Scratch};
use crate::fmi::{Instance, VarType};
use crate::system::{ByType, Group, System, UnitPlan};

/// The exact values of one unit's outputs that their `f64` does not carry,
/// by output index: each list is as long as the unit's outputs when it reads
/// an output of that carrier, else empty.
#[derive(Clone, Debug, Default)]
pub struct Exact {
    /// String outputs.
    pub strings: Vec<String>,
    /// FMI 3.0 `Int64` and `UInt32` outputs.
    pub int64: Vec<i64>,
    /// FMI 3.0 `UInt64` outputs.
    pub uint64: Vec<u64>,
    /// FMI 3.0 `Binary` outputs.
    pub binary: Vec<Vec<u8>>,
}

impl Exact {
    /// The lists `p`'s outputs need.
    pub(super) fn for_unit(p: &UnitPlan) -> Exact {
        let g = &p.output_groups;
        let n = |g: &Group| if g.vrs.is_empty() { 0 } else { p.outputs.len() };
        Exact {
            strings: vec![String::new(); n(&g.string)],
            int64: vec![0; n(&g.int64)],
            uint64: vec![0; n(&g.uint64)],
            binary: vec![Vec::new(); n(&g.binary)],
        }
    }

    /// Append output `k` of carrier `ty` as `results.csv` writes it, if its
    /// carrier is one kept here (`false`: it is not): a String quoted per RFC
    /// 4180, an Int64 or UInt64 in decimal, a Binary in lower-case hex.
    pub fn write(&self, ty: VarType, k: usize, line: &mut String) -> bool {
        use std::fmt::Write as _;
        match ty {
            VarType::String => line.push_str(&crate::observer::csv_quoted(&self.strings[k])),
            VarType::Int64 => {
                let _ = write!(line, "{}", self.int64[k]);
            }
            VarType::UInt64 => {
                let _ = write!(line, "{}", self.uint64[k]);
            }
            VarType::Binary => line.push_str(&crate::fmi::md::hex(&self.binary[k])),
            _ => return false,
        }
        true
    }
}

/// Scratch buffers for the non-Real values of one unit.
#[derive(Default, Clone)]
pub(super) struct TypedScratch {
    reals: Vec<f64>,
    ints: Vec<i32>,
    bools: Vec<bool>,
    strs: Vec<String>,
    i64s: Vec<i64>,
    u64s: Vec<u64>,
    bins: Vec<Vec<u8>>,
}

fn gather_f64(g: &Group, src: impl Fn(usize) -> f64, buf: &mut Vec<f64>) {
    buf.clear();
    buf.extend(g.at.iter().map(|&k| src(k)));
}

/// What is read of one unit at a communication point. Outputs that feed
/// nothing during the run (no connection reads them, and they are not the
/// cycle variable, a settling or energy signal, a `power_loss` or a coupling's
/// kinematics) are needed only where they are shown: at recorded points
/// ([`Master::read_recorded`]). A unit defers them only when that later read
/// sees the unit as its last read at the point did, and its every-point read
/// still calls `fmi2GetReal` (a unit may compute its outputs there):
/// it has a Real output that is needed, and no input is set after its last
/// read at a point (it has no inputs, or the propagation reads it again after
/// setting them: feedthrough or a recorded input).
#[derive(Clone, Debug, Default)]
pub(super) struct ReadPlan {
    /// Whether some outputs wait for the recorded points.
    pub defer: bool,
    /// With `defer`: the outputs read at every point.
    pub every: ByType,
    /// With `defer`: the outputs read only at the recorded points.
    pub recorded: ByType,
}

/// The [`ReadPlan`] of every unit of `sys`.
pub(super) fn read_plans(sys: &System) -> Vec<ReadPlan> {
    let mut needed: Vec<Vec<bool>> = sys.units.iter().map(|p| vec![false; p.outputs.len()]).collect();
    for p in &sys.units {
        for i in &p.inputs {
            needed[i.src_unit][i.src_out] = true;
        }
    }
    let signals = sys.cycle_variable.iter().chain(&sys.settle_signals).chain(sys.settle_energy.iter().flatten());
    for &(u, o) in signals {
        needed[u][o] = true;
    }
    for (u, p) in sys.units.iter().enumerate() {
        if let Some(o) = p.power_loss {
            needed[u][o] = true;
        }
    }
    for c in &sys.couplings {
        for &o in &c.known_src {
            needed[c.motion_unit][o] = true;
        }
    }
    sys.units
        .iter()
        .zip(&needed)
        .map(|(p, needed)| {
            let some_wait = needed.iter().any(|&n| !n);
            let real_read = needed.iter().zip(&p.output_types).any(|(&n, &t)| n && t == VarType::Real);
            let read_last = p.inputs.is_empty() || p.has_feedthrough() || p.reads_connected_input;
            if !(some_wait && real_read && read_last) {
                return ReadPlan::default();
            }
            let g = &p.output_groups;
            ReadPlan { defer: true, every: g.subset(|k| needed[k]), recorded: g.subset(|k| !needed[k]) }
        })
        .collect()
}

/// Read the outputs of unit `p` that `plan` reads at every point (all of
/// them without `defer`, or when `all`) into `out` and `exact`.
pub(super) fn read_point_into(p: &UnitPlan, plan: &ReadPlan, all: bool, inst: &mut Instance, s: &mut TypedScratch, out: &mut [f64], exact: &mut Exact) -> Result<(), Failure> {
    if plan.defer && !all {
        read_groups_into(&plan.every, inst, s, out, exact)
    } else {
        read_unit_into(p, inst, s, out, exact)
    }
}

/// Read every output of the unit `p` plans (instance `inst`, scratch `s`)
/// into `out` and `exact` ([`Master::read_unit`]; a free function so that the
/// propagation's levels can read several units at once, [`super::parallel`]).
pub(super) fn read_unit_into(p: &UnitPlan, inst: &mut Instance, s: &mut TypedScratch, out: &mut [f64], exact: &mut Exact) -> Result<(), Failure> {
    let g = &p.output_groups;
    if g.only_real() {
        return inst.get_real(&p.outputs, out).map_err(Failure::Call);
    }
    read_groups_into(g, inst, s, out, exact)
}

/// Read the outputs of `g` (a unit's, or part of them) into their places in
/// `out` and `exact`: one call per type, Reals first.
fn read_groups_into(g: &ByType, inst: &mut Instance, s: &mut TypedScratch, out: &mut [f64], exact: &mut Exact) -> Result<(), Failure> {
    if !g.real.vrs.is_empty() {
        s.reals.resize(g.real.vrs.len(), 0.0);
        inst.get_real(&g.real.vrs, &mut s.reals).map_err(Failure::Call)?;
        for (&k, &x) in g.real.at.iter().zip(&s.reals) {
            out[k] = x;
        }
    }
    if !g.integer.vrs.is_empty() {
        s.ints.resize(g.integer.vrs.len(), 0);
        inst.get_integer(&g.integer.vrs, &mut s.ints).map_err(Failure::Call)?;
        for (&k, &x) in g.integer.at.iter().zip(&s.ints) {
            out[k] = f64::from(x);
        }
    }
    if !g.boolean.vrs.is_empty() {
        s.bools.resize(g.boolean.vrs.len(), false);
        inst.get_boolean(&g.boolean.vrs, &mut s.bools).map_err(Failure::Call)?;
        for (&k, &b) in g.boolean.at.iter().zip(&s.bools) {
            out[k] = if b { 1.0 } else { 0.0 };
        }
    }
    if !g.string.vrs.is_empty() {
        s.strs.resize(g.string.vrs.len(), String::new());
        inst.get_string(&g.string.vrs, &mut s.strs).map_err(Failure::Call)?;
        for (&k, x) in g.string.at.iter().zip(&s.strs) {
            exact.strings[k].clone_from(x);
        }
    }
    if !g.int64.vrs.is_empty() {
        s.i64s.resize(g.int64.vrs.len(), 0);
        inst.get_int64(&g.int64.vrs, &mut s.i64s).map_err(Failure::Call)?;
        for (&k, &x) in g.int64.at.iter().zip(&s.i64s) {
            exact.int64[k] = x;
            out[k] = x as f64;
        }
    }
    if !g.uint64.vrs.is_empty() {
        s.u64s.resize(g.uint64.vrs.len(), 0);
        inst.get_uint64(&g.uint64.vrs, &mut s.u64s).map_err(Failure::Call)?;
        for (&k, &x) in g.uint64.at.iter().zip(&s.u64s) {
            exact.uint64[k] = x;
            out[k] = x as f64;
        }
    }
    if !g.binary.vrs.is_empty() {
        s.bins.resize(g.binary.vrs.len(), Vec::new());
        inst.get_binary(&g.binary.vrs, &mut s.bins).map_err(Failure::Call)?;
        for (&k, x) in g.binary.at.iter().zip(&s.bins) {
            exact.binary[k].clone_from(x);
        }
    }
    Ok(())
}

/// Set every connected input of unit `u` (instance `inst`, scratch `sc` and
/// `s`) to its source's current output in `out` and `exact`
/// ([`Master::set_unit_inputs`]; free for the propagation's levels).
pub(super) fn set_unit_inputs_from(
    sys: &System,
    u: usize,
    inst: &mut Instance,
    sc: &mut Scratch,
    s: &mut TypedScratch,
    out: &[Vec<f64>],
    exact: &[Exact],
) -> Result<(), Failure> {
    let p = &sys.units[u];
    for (j, i) in p.inputs.iter().enumerate() {
        sc.values[j] = out[i.src_unit][i.src_out];
    }
    let g = &p.input_groups;
    if g.only_real() {
        return inst.set_real(&sc.vrs, &sc.values).map_err(Failure::Call);
    }
    if !g.real.vrs.is_empty() {
        gather_f64(&g.real, |j| sc.values[j], &mut s.reals);
        inst.set_real(&g.real.vrs, &s.reals).map_err(Failure::Call)?;
    }
    if !g.integer.vrs.is_empty() {
        s.ints.clear();
        s.ints.extend(g.integer.at.iter().map(|&j| sc.values[j] as i32));
        inst.set_integer(&g.integer.vrs, &s.ints).map_err(Failure::Call)?;
    }
    if !g.boolean.vrs.is_empty() {
        s.bools.clear();
        s.bools.extend(g.boolean.at.iter().map(|&j| sc.values[j] != 0.0));
        inst.set_boolean(&g.boolean.vrs, &s.bools).map_err(Failure::Call)?;
    }
    if !g.string.vrs.is_empty() {
        let texts: Vec<&str> = g
            .string
            .at
            .iter()
            .map(|&j| {
                let i = &p.inputs[j];
                exact[i.src_unit].strings[i.src_out].as_str()
            })
            .collect();
        inst.set_string(&g.string.vrs, &texts).map_err(Failure::Call)?;
    }
    // 64-bit inputs from their source's exact value, widened (`system`
    // admits only connections whose every source value fits the input).
    let src_type = |j: usize| {
        let i = &p.inputs[j];
        (sys.units[i.src_unit].output_types[i.src_out], &exact[i.src_unit], i.src_out, sc.values[j])
    };
    if !g.int64.vrs.is_empty() {
        s.i64s.clear();
        s.i64s.extend(g.int64.at.iter().map(|&j| match src_type(j) {
            (VarType::Int64, e, k, _) => e.int64[k],
            // An Integer (i32) or Enumeration: exact in the f64.
            (_, _, _, x) => x as i64,
        }));
        inst.set_int64(&g.int64.vrs, &s.i64s).map_err(Failure::Call)?;
    }
    if !g.uint64.vrs.is_empty() {
        s.u64s.clear();
        s.u64s.extend(g.uint64.at.iter().map(|&j| match src_type(j) {
            (VarType::UInt64, e, k, _) => e.uint64[k],
            // A UInt32 (non-negative i64) or unsigned narrower integer.
            (VarType::Int64, e, k, _) => e.int64[k] as u64,
            (_, _, _, x) => x as u64,
        }));
        inst.set_uint64(&g.uint64.vrs, &s.u64s).map_err(Failure::Call)?;
    }
    if !g.binary.vrs.is_empty() {
        let bytes: Vec<&[u8]> = g
            .binary
            .at
            .iter()
            .map(|&j| {
                let i = &p.inputs[j];
                exact[i.src_unit].binary[i.src_out].as_slice()
            })
            .collect();
        inst.set_binary(&g.binary.vrs, &bytes).map_err(Failure::Call)?;
    }
    Ok(())
}

/// Set the Real inputs of the unit `p` plans (instance `inst`) to the step's
/// values in its scratch `sc` (`values`, by input index; the other inputs stay
/// as the propagation set them).
pub(super) fn set_real_inputs_of(p: &UnitPlan, inst: &mut Instance, sc: &Scratch, s: &mut TypedScratch) -> Result<(), Failure> {
    let g = &p.input_groups;
    if g.only_real() {
        return inst.set_real(&sc.vrs, &sc.values).map_err(Failure::Call);
    }
    gather_f64(&g.real, |j| sc.values[j], &mut s.reals);
    if g.real.vrs.is_empty() {
        return Ok(());
    }
    inst.set_real(&g.real.vrs, &s.reals).map_err(Failure::Call)
}

impl Master<'_> {
    /// Read the outputs of unit `u` a point needs into `self.out[u]` (and
    /// `self.exact[u]`): every output, or without those it defers ([`ReadPlan`]).
    pub(super) fn read_unit(&mut self, u: usize) -> Result<(), Failure> {
        read_point_into(&self.sys.units[u], &self.reads[u], self.read_all, &mut self.inst[u], &mut self.typed[u], &mut self.out[u], &mut self.exact[u])
    }

    /// Whether unit `u` leaves some outputs to [`Master::read_recorded`] now.
    pub(super) fn defers(&self, u: usize) -> bool {
        self.reads[u].defer && !self.read_all
    }

    /// Read the outputs every unit deferred ([`ReadPlan`]), after the
    /// propagation of a point that is recorded: then every output is current.
    pub(super) fn read_recorded(&mut self) -> Result<(), Failure> {
        for u in 0..self.inst.len() {
            if self.defers(u) {
                read_groups_into(&self.reads[u].recorded, &mut self.inst[u], &mut self.typed[u], &mut self.out[u], &mut self.exact[u])?;
            }
        }
        self.recorded_fresh = true;
        Ok(())
    }

    /// Set every connected input of unit `u` to its source's current output.
    pub(super) fn set_unit_inputs(&mut self, u: usize) -> Result<(), Failure> {
        set_unit_inputs_from(self.sys, u, &mut self.inst[u], &mut self.scratch[u], &mut self.typed[u], &self.out, &self.exact)
    }

    /// The exact outputs back to the last accepted point (after a rollback).
    pub(super) fn restore_exact(&mut self) {
        for (d, s) in self.exact.iter_mut().zip(&self.accepted_exact) {
            d.clone_from(s);
        }
    }

    /// The exact outputs of the point just accepted, for a later rollback.
    pub(super) fn accept_exact(&mut self) {
        for (d, s) in self.accepted_exact.iter_mut().zip(&self.exact) {
            d.clone_from(s);
        }
    }
}
