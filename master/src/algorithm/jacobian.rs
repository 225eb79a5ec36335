//! Interface-Jacobian coupling at run time (method, references and limits in
//! [`crate::coupling`]): at every attempt of a step, after the states are
//! saved (or restored) and before the input polynomials and any
//! `fmi2DoStep`, the force unit's directional derivatives are evaluated at
//! the current point and set on the motion unit's `<F_in>__d_<k>` inputs.
//! Coupled force connections get the polynomial `P_F - J (P_k - k(t))` (the
//! extrapolated force minus the part the linearisation accounts for;
//! zero-order hold at `extrapolation = 0`); their defect is taken against the
//! linearised prediction `P_F(h) + J (k(t + h) - P_k(h))`.
//!
//! With the worker pool (`threads > 1`) the force units evaluate their
//! Jacobians at once ([`super::parallel`]) when no force unit is also a
//! motion unit; the checks and the motion units' inputs follow in coupling
//! order, so values and the first failure are the serial order's.
//!
//! Architecture invariant: without `[[coupling]]` tables nothing here calls a
//! unit or changes a value.

use super::{Failure, Master};
use crate::coupling::{CouplingPlan, CouplingState};
use crate::fmi::Instance;
use crate::system::System;

/// Whether the force units' Jacobians are independent of one another (may be
/// evaluated at once): no force unit is a motion unit, whose inputs they set.
pub(super) fn jacobians_independent(sys: &System) -> bool {
    sys.couplings.iter().all(|a| sys.couplings.iter().all(|b| a.force_unit != b.motion_unit))
}

/// The partial inputs of one motion unit over all couplings, set in one
/// `fmi2SetReal` ([`Master::set_coupled_partials`]).
#[derive(Clone, Debug)]
pub(super) struct PartialBatch {
    motion_unit: usize,
    /// The `<F_in>__d_<k>` inputs: couplings in order, each coupling's partials in order.
    vrs: Vec<crate::fmi::VarRef>,
    /// For each: (coupling, index into its partials).
    from: Vec<(usize, usize)>,
    /// The values of the call (a buffer).
    values: Vec<f64>,
}

/// The batches of [`Master::set_coupled_partials`], one per motion unit in
/// the order of its first coupling; none when the Jacobians are not
/// independent (a force unit is a motion unit: then each coupling's partials
/// are set before the next Jacobian is evaluated, as before batching).
pub(super) fn partial_batches(sys: &System) -> Vec<PartialBatch> {
    if !jacobians_independent(sys) {
        return Vec::new();
    }
    let mut batches: Vec<PartialBatch> = Vec::new();
    for (c, plan) in sys.couplings.iter().enumerate() {
        let k = match batches.iter().position(|b| b.motion_unit == plan.motion_unit) {
            Some(k) => k,
            None => {
                batches.push(PartialBatch { motion_unit: plan.motion_unit, vrs: Vec::new(), from: Vec::new(), values: Vec::new() });
                batches.len() - 1
            }
        };
        let b = &mut batches[k];
        for (i, q) in plan.partials.iter().enumerate() {
            b.vrs.push(q.vr);
            b.from.push((c, i));
            b.values.push(0.0);
        }
    }
    batches
}

/// One partial `dF/dk` of a coupled force input: its coupling, the force's
/// unknown, the known, and the motion unit's output feeding that known.
#[derive(Clone, Copy, Debug)]
pub(super) struct ForceTerm {
    coupling: usize,
    unknown: usize,
    known: usize,
    known_src: usize,
}

/// Per unit, per input: the partials of a coupled force input, in the order
/// [`Master::coupled_force_poly`] subtracts them (couplings in scenario order,
/// each coupling's partials of that force in order); empty for other inputs.
/// Made once per run: the search over every coupling at every input and
/// attempt cost 16k instructions an attempt of the inline-4.
pub(super) fn force_terms(sys: &System) -> Vec<Vec<Vec<ForceTerm>>> {
    sys.units
        .iter()
        .enumerate()
        .map(|(u, p)| {
            (0..p.inputs.len())
                .map(|j| {
                    let mut terms = Vec::new();
                    for (c, plan) in sys.couplings.iter().enumerate() {
                        if plan.motion_unit != u {
                            continue;
                        }
                        let Some(fi) = plan.forces.iter().position(|f| f.input == j) else {
                            continue;
                        };
                        let unknown = plan.forces[fi].unknown;
                        for q in plan.partials.iter().filter(|q| q.force == fi) {
                            terms.push(ForceTerm { coupling: c, unknown, known: q.known, known_src: plan.known_src[q.known] });
                        }
                    }
                    terms
                })
                .collect()
        })
        .collect()
}

/// The Jacobian of coupling `plan`'s force outputs with respect to its
/// kinematic inputs at the current point, into `st`: one
/// `fmi2GetDirectionalDerivative` of the force unit `inst` per known, unit seed.
pub(super) fn force_jacobian(plan: &CouplingPlan, inst: &mut Instance, st: &mut CouplingState) -> Result<(), Failure> {
    let nk = plan.knowns.len();
    for k in 0..nk {
        st.seed.iter_mut().for_each(|s| *s = 0.0);
        st.seed[k] = 1.0;
        inst.directional_derivative(&plan.unknowns, &plan.knowns, &st.seed, &mut st.column).map_err(Failure::Call)?;
        for (u, &d) in st.column.iter().enumerate() {
            st.jac[u * nk + k] = d;
        }
    }
    Ok(())
}

impl Master<'_> {
    /// Interface-Jacobian coupling ([`crate::coupling`]): at every attempt of a step
    /// from `t`, after the states are saved (or restored) and before the input
    /// polynomials and `fmi2DoStep`, evaluate each force unit's Jacobian of its
    /// coupled force outputs with respect to its coupled kinematic inputs at the
    /// current point (one `fmi2GetDirectionalDerivative` per known, unit seed) and
    /// set it on the motion unit's `<F_in>__d_<k>` inputs. No-op without couplings.
    pub(super) fn step_start_hook(&mut self, t: f64) -> Result<(), Failure> {
        // The buffer the master keeps (no allocation per attempt), all `None`.
        let mut evaluated = std::mem::take(&mut self.evaluated);
        evaluated.clear();
        evaluated.resize(self.sys.couplings.len(), None);
        let r = self.set_coupled_partials(t, &mut evaluated);
        self.evaluated = evaluated;
        r
    }

    /// [`Master::step_start_hook`] with the Jacobians `evaluated` already (on the
    /// worker pool, [`super::step`]): in coupling order, each coupling's Jacobian
    /// (its result if evaluated, else evaluated here), checked and set on the
    /// motion unit; the first failure in that order is returned. When the
    /// Jacobians are independent ([`jacobians_independent`]) the partials of
    /// all couplings go to each motion unit in one `fmi2SetReal` after the
    /// last Jacobian ([`PartialBatch`]): the same values (plain inputs, each
    /// set once), one call instead of one per coupling.
    pub(super) fn set_coupled_partials(&mut self, t: f64, evaluated: &mut [Option<Result<(), Failure>>]) -> Result<(), Failure> {
        let sys = self.sys;
        let batched = !self.partial_batches.is_empty();
        for (c, plan) in sys.couplings.iter().enumerate() {
            match evaluated[c].take() {
                Some(r) => r?,
                None => force_jacobian(plan, &mut self.inst[plan.force_unit], &mut self.cpl[c])?,
            }
            let st = &mut self.cpl[c];
            for (i, q) in plan.partials.iter().enumerate() {
                let d = st.get(plan, plan.forces[q.force].unknown, q.known);
                if !d.is_finite() {
                    return Err(Failure::NonFinite {
                        unit: sys.units[plan.force_unit].name.clone(),
                        variable: format!("directional derivative for `{}`", q.name),
                        value: d,
                        time: t,
                    });
                }
                st.partial_values[i] = d;
            }
            if !batched {
                self.inst[plan.motion_unit]
                    .set_real(&st.partial_vrs, &st.partial_values)
                    .map_err(Failure::Call)?;
            }
        }
        for b in &mut self.partial_batches {
            for (v, &(c, i)) in b.values.iter_mut().zip(&b.from) {
                *v = self.cpl[c].partial_values[i];
            }
            self.inst[b.motion_unit].set_real(&b.vrs, &b.values).map_err(Failure::Call)?;
        }
        Ok(())
    }

    /// Taylor coefficients `(c1, c2)` of the polynomial passed for coupled force
    /// input `j` of motion unit `u`: `P_F(tau) - sum_k J (P_k(tau) - k(t))` with
    /// `P` the order-`p` extrapolations of the force and of the kinematics, so
    /// that the motion unit's `F_in(tau) + sum_k J (k(tau) - k(t))` is
    /// `P_F(tau) + sum_k J (k(tau) - P_k(tau))` ([`crate::coupling`]). `terms`:
    /// the input's partials ([`force_terms`]), in the order they are subtracted;
    /// `polys`: the attempt's polynomials of the outputs (`History::poly`).
    pub(super) fn coupled_force_poly(
        sys: &System,
        polys: &[Vec<(f64, f64)>],
        cpl: &[crate::coupling::CouplingState],
        terms: &[ForceTerm],
        u: usize,
        j: usize,
        p_order: usize,
    ) -> (f64, f64) {
        let i = &sys.units[u].inputs[j];
        let (mut c1, mut c2) = polys[i.src_unit][i.src_out];
        if c1 == 0.0 && c2 == 0.0 && p_order == 0 {
            return (0.0, 0.0);
        }
        for t in terms {
            let plan = &sys.couplings[t.coupling];
            let jac = cpl[t.coupling].get(plan, t.unknown, t.known);
            let (k1, k2) = polys[u][t.known_src];
            c1 -= jac * k1;
            c2 -= jac * k2;
        }
        (c1, c2)
    }

    /// After a step with couplings: the prediction of each coupled force at the
    /// step end is the linearised force the motion unit used,
    /// `P_F(h) + sum_k J (k(t + h) - P_k(h))` (the polynomial part was set by
    /// `set_inputs` as `pred_end`), not the extrapolation alone.
    pub(super) fn coupled_predictions(&mut self) {
        let sys = self.sys;
        let before = self.hist.newest();
        for (c, plan) in sys.couplings.iter().enumerate() {
            let st = &self.cpl[c];
            let mu = plan.motion_unit;
            let s = &mut self.scratch[mu];
            for q in &plan.partials {
                let f = &plan.forces[q.force];
                let ko = plan.known_src[q.known];
                s.pred_end[f.input] = crate::coupling::predict(
                    s.pred_end[f.input],
                    std::iter::once((
                        st.get(plan, f.unknown, q.known),
                        self.out[mu][ko],
                        before[mu][ko],
                    )),
                );
            }
        }
    }

}
