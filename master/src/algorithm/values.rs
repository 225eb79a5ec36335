//! Values of every FMI 2.0 type between the units: a unit's outputs are read
//! and its connected inputs set with the `fmi2Get*`/`fmi2Set*` function of
//! each type ([`crate::system::ByType`]). The master keeps every value but
//! Strings as an `f64` (Integers and Enumerations exactly, Booleans as 0/1),
//! so history, propagation, observers and rollback treat them alike; Strings
//! live beside them (`Master::strings`, by output index) and are restored on
//! rollback from the last accepted point. A unit whose values are all Real
//! makes exactly one `fmi2GetReal`/`fmi2SetReal` of all of them, as before
//! there were other types.
//!
//! Discrete signals (every non-Real, and Reals that are not `continuous`) are
//! held over a step: they are set at the communication points only (by the
//! propagation) and never extrapolated ([`super::step`]) nor counted in the
//! error estimate ([`super::error`]).
//!
//! Architecture invariant: moves values only; never decides anything.

use super::{Failure, Master};
use crate::system::Group;

/// Scratch buffers for the non-Real values of one unit.
#[derive(Default, Clone)]
pub(super) struct TypedScratch {
    reals: Vec<f64>,
    ints: Vec<i32>,
    bools: Vec<bool>,
    strs: Vec<String>,
}

fn gather_f64(g: &Group, src: impl Fn(usize) -> f64, buf: &mut Vec<f64>) {
    buf.clear();
    buf.extend(g.at.iter().map(|&k| src(k)));
}

impl Master<'_> {
    /// Read every output of unit `u` into `self.out[u]` (and `self.strings[u]`).
    pub(super) fn read_unit(&mut self, u: usize) -> Result<(), Failure> {
        let p = &self.sys.units[u];
        let g = &p.output_groups;
        let inst = &mut self.inst[u];
        if g.only_real() {
            return inst.get_real(&p.outputs, &mut self.out[u]).map_err(Failure::Call);
        }
        let s = &mut self.typed[u];
        let out = &mut self.out[u];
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
            let strings = &mut self.strings[u];
            for (&k, x) in g.string.at.iter().zip(&s.strs) {
                strings[k].clone_from(x);
            }
        }
        Ok(())
    }

    /// Set every connected input of unit `u` to its source's current output.
    pub(super) fn set_unit_inputs(&mut self, u: usize) -> Result<(), Failure> {
        let p = &self.sys.units[u];
        let sc = &mut self.scratch[u];
        for (j, i) in p.inputs.iter().enumerate() {
            sc.values[j] = self.out[i.src_unit][i.src_out];
        }
        let g = &p.input_groups;
        let inst = &mut self.inst[u];
        if g.only_real() {
            return inst.set_real(&sc.vrs, &sc.values).map_err(Failure::Call);
        }
        let s = &mut self.typed[u];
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
                    self.strings[i.src_unit][i.src_out].as_str()
                })
                .collect();
            inst.set_string(&g.string.vrs, &texts).map_err(Failure::Call)?;
        }
        Ok(())
    }

    /// Set the Real inputs of unit `u` to the step's values in its scratch
    /// (`values`, by input index; the other inputs stay as the propagation set them).
    pub(super) fn set_real_inputs(&mut self, u: usize) -> Result<(), Failure> {
        let p = &self.sys.units[u];
        let sc = &self.scratch[u];
        let g = &p.input_groups;
        if g.only_real() {
            return self.inst[u].set_real(&sc.vrs, &sc.values).map_err(Failure::Call);
        }
        let s = &mut self.typed[u];
        gather_f64(&g.real, |j| sc.values[j], &mut s.reals);
        if g.real.vrs.is_empty() {
            return Ok(());
        }
        self.inst[u].set_real(&g.real.vrs, &s.reals).map_err(Failure::Call)
    }

    /// The String outputs back to the last accepted point (after a rollback).
    pub(super) fn restore_strings(&mut self) {
        for (d, s) in self.strings.iter_mut().zip(&self.accepted_strings) {
            d.clone_from(s);
        }
    }

    /// The String outputs of the point just accepted, for a later rollback.
    pub(super) fn accept_strings(&mut self) {
        for (d, s) in self.accepted_strings.iter_mut().zip(&self.strings) {
            d.clone_from(s);
        }
    }
}
