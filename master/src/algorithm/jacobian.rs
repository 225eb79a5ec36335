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

use super::extrapolation::History;
use super::parallel::{panicked, Phase};
use super::{Failure, Master};
use crate::coupling::{CouplingPlan, CouplingState};
use crate::fmi::Instance;
use crate::system::System;

/// The Jacobian of coupling `plan`'s force outputs with respect to its
/// kinematic inputs at the current point, into `st`: one
/// `fmi2GetDirectionalDerivative` of the force unit `inst` per known, unit seed.
fn force_jacobian(plan: &CouplingPlan, inst: &mut Instance, st: &mut CouplingState) -> Result<(), Failure> {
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
        let sys = self.sys;
        if sys.couplings.is_empty() {
            return Ok(());
        }
        // On the pool: every force unit's Jacobians at once (they are independent
        // when no force unit is also a motion unit, whose inputs the Jacobians set).
        let independent = sys.couplings.iter().all(|a| sys.couplings.iter().all(|b| a.force_unit != b.motion_unit));
        let mut evaluated: Vec<Option<Result<(), Failure>>> = vec![None; sys.couplings.len()];
        if let (Some(workers), true) = (self.workers.as_mut(), independent) {
            struct JacobianJob<'a> {
                u: usize,
                inst: &'a mut crate::fmi::Instance,
                /// This unit's couplings: index and state.
                couplings: Vec<(usize, &'a mut crate::coupling::CouplingState)>,
                results: Vec<(usize, Result<(), Failure>)>,
            }
            let mut by_unit: Vec<Vec<(usize, &mut crate::coupling::CouplingState)>> =
                (0..self.inst.len()).map(|_| Vec::new()).collect();
            for (c, st) in self.cpl.iter_mut().enumerate() {
                by_unit[sys.couplings[c].force_unit].push((c, st));
            }
            let mut jobs: Vec<JacobianJob> = self
                .inst
                .iter_mut()
                .zip(by_unit)
                .enumerate()
                .filter(|(_, (_, cs))| !cs.is_empty())
                .map(|(u, (inst, couplings))| JacobianJob { u, inst, couplings, results: Vec::new() })
                .collect();
            workers.run(
                Phase::Jacobian,
                &mut jobs,
                |j| j.u,
                |j| {
                    j.results.clear();
                    for (c, st) in j.couplings.iter_mut() {
                        let r = force_jacobian(&sys.couplings[*c], j.inst, st);
                        let failed = r.is_err();
                        j.results.push((*c, r));
                        if failed {
                            // The serial order makes no later call of this unit.
                            break;
                        }
                    }
                },
                |j| {
                    let c = j.couplings[j.results.len().min(j.couplings.len() - 1)].0;
                    j.results.push((c, Err(Failure::Call(panicked(&j.inst.name, "fmi2GetDirectionalDerivative", t)))));
                },
            );
            for j in jobs {
                for (c, r) in j.results {
                    evaluated[c] = Some(r);
                }
            }
        }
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
            self.inst[plan.motion_unit]
                .set_real(&st.partial_vrs, &st.partial_values)
                .map_err(Failure::Call)?;
        }
        Ok(())
    }

    /// Taylor coefficients `(c1, c2)` of the polynomial passed for coupled force
    /// input `j` of motion unit `u`: `P_F(tau) - sum_k J (P_k(tau) - k(t))` with
    /// `P` the order-`p` extrapolations of the force and of the kinematics, so
    /// that the motion unit's `F_in(tau) + sum_k J (k(tau) - k(t))` is
    /// `P_F(tau) + sum_k J (k(tau) - P_k(tau))` ([`crate::coupling`]).
    pub(super) fn coupled_force_poly(
        sys: &System,
        hist: &History,
        cpl: &[crate::coupling::CouplingState],
        u: usize,
        j: usize,
        p_order: usize,
    ) -> (f64, f64) {
        let i = &sys.units[u].inputs[j];
        let (mut c1, mut c2) = hist.poly(i.src_unit, i.src_out, p_order);
        if c1 == 0.0 && c2 == 0.0 && p_order == 0 {
            return (0.0, 0.0);
        }
        for (c, plan) in sys.couplings.iter().enumerate() {
            if plan.motion_unit != u {
                continue;
            }
            let Some(fi) = plan.forces.iter().position(|f| f.input == j) else {
                continue;
            };
            let unknown = plan.forces[fi].unknown;
            for q in plan.partials.iter().filter(|q| q.force == fi) {
                let jac = cpl[c].get(plan, unknown, q.known);
                let (k1, k2) = hist.poly(u, plan.known_src[q.known], p_order);
                c1 -= jac * k1;
                c2 -= jac * k2;
            }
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
