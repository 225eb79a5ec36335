//! Propagation at a communication point: read the units' outputs, then set
//! each unit's connected inputs and read its feedthrough outputs again in the
//! order of direct feedthrough ([`crate::system::Ordering`]); algebraic loops
//! (cycles of feedthrough) are iterated as a fixed point until no value
//! changes by more than `tol * (1 + |y|)`, or fail after `max_iter` sweeps.
//! Inputs whose source feeds through are thereby set with the source's actual
//! output before that output is read, so a force computed from an
//! extrapolated position is never passed on.
//!
//! With the worker pool (`threads > 1`, [`super::parallel`]) and no algebraic
//! loop, the units go level by level ([`crate::system::Ordering::levels`]):
//! the units of a level set their inputs and read their outputs at once, each
//! into its own output slots (lent to it for the level), reading only outputs
//! no unit of the level rewrites; so every value is the serial order's. A
//! failure is the serial order's too: after a unit fails, only units earlier
//! in the propagation order are propagated, and the failure reported is that
//! of the earliest failing unit (later units of its level may have been
//! called as well). Loops stay serial.
//!
//! Architecture invariant: works at one time point; never steps a unit and
//! never touches the history or the step size.

use super::{Failure, Master};

impl Master<'_> {
    /// Read every output, then set inputs and re-read feedthrough units in
    /// feedthrough order; iterate algebraic loops to a fixed point.
    pub fn propagate(&mut self, t: f64, tol: f64, max_iter: u32) -> Result<(), Failure> {
        self.read_outputs(t, false)?;
        self.propagate_inputs(t, tol, max_iter)
    }

    /// [`Master::propagate`] without the initial read (outputs are already current).
    pub(super) fn propagate_inputs(&mut self, t: f64, tol: f64, max_iter: u32) -> Result<(), Failure> {
        self.propagate_inputs_except(t, tol, max_iter, None)
    }

    /// [`Master::propagate_inputs`], leaving out unit `skip` (one that asked to stop).
    pub(super) fn propagate_inputs_except(&mut self, t: f64, tol: f64, max_iter: u32, skip: Option<usize>) -> Result<(), Failure> {
        let sys = self.sys;
        let order = &sys.ordering.propagation;
        let has_loops = sys.ordering.has_loops;
        if !has_loops && self.workers.is_some() {
            return self.propagate_levels(t, skip);
        }
        let mut iter = 0;
        loop {
            iter += 1;
            let mut residual: f64 = 0.0;
            let mut scale_ok = true;
            for &u in order {
                if skip == Some(u) {
                    continue;
                }
                let p = &sys.units[u];
                self.set_unit_inputs(u)?;
                if p.has_feedthrough() {
                    if has_loops {
                        self.scratch[u].old.copy_from_slice(&self.out[u]);
                    }
                    self.read_unit(u)?;
                    if has_loops {
                        for (a, b) in self.scratch[u].old.iter().zip(&self.out[u]) {
                            let d = (a - b).abs();
                            residual = residual.max(d);
                            if d > tol * (1.0 + b.abs()) || !d.is_finite() {
                                scale_ok = false;
                            }
                        }
                    }
                } else if p.reads_connected_input && !self.defers(u) {
                    // A recorded input shows the value just set (its outputs are unchanged;
                    // a unit that defers its recorded values reads them at recorded points).
                    self.read_unit(u)?;
                }
            }
            if !has_loops || (scale_ok && iter > 1) {
                return Ok(());
            }
            if iter >= max_iter {
                let units = sys
                    .units
                    .iter()
                    .filter(|p| p.has_feedthrough())
                    .map(|p| format!("`{}`", p.name))
                    .collect::<Vec<_>>()
                    .join(", ");
                return Err(Failure::LoopNotConverged {
                    units,
                    iterations: iter,
                    residual,
                    time: t,
                });
            }
        }
    }

    /// The propagation without loops on the worker pool, level by level (module docs).
    fn propagate_levels(&mut self, t: f64, skip: Option<usize>) -> Result<(), Failure> {
        let position = std::mem::take(&mut self.propagation_position);
        let r = self.propagate_levels_at(t, skip, &position);
        self.propagation_position = position;
        r
    }

    /// [`Master::propagate_levels`] with the units' places in the propagation order.
    fn propagate_levels_at(&mut self, t: f64, skip: Option<usize>, position: &[usize]) -> Result<(), Failure> {
        let sys = self.sys;
        // The earliest failure so far: its place in the propagation order, and what it was.
        let mut first: Option<(usize, Failure)> = None;
        // As in the serial propagation: read again after the inputs are set.
        let rereads = |u: usize, defers: bool| sys.units[u].has_feedthrough() || (sys.units[u].reads_connected_input && !defers);
        let mut members = Vec::new();
        for level in &sys.ordering.levels {
            members.clear();
            members.extend(level.iter().copied().filter(|&u| {
                skip != Some(u) && first.as_ref().is_none_or(|(k, _)| position[u] < *k)
            }));
            let failed = |u: usize, f: Failure, first: &mut Option<(usize, Failure)>| {
                let k = position[u];
                if first.as_ref().is_none_or(|(k0, _)| k < *k0) {
                    *first = Some((k, f));
                }
            };
            if members.len() == 1 {
                let u = members[0];
                let again = rereads(u, self.defers(u));
                let r = self.set_unit_inputs(u).and_then(|()| if again { self.read_unit(u) } else { Ok(()) });
                if let Err(f) = r {
                    failed(u, f, &mut first);
                }
                continue;
            }
            struct LevelJob<'a> {
                u: usize,
                inst: &'a mut crate::fmi::Instance,
                scratch: &'a mut super::Scratch,
                typed: &'a mut super::values::TypedScratch,
                out: Vec<f64>,
                exact: super::values::Exact,
                plan: &'a super::values::ReadPlan,
                result: Result<(), Failure>,
            }
            let read_all = self.read_all;
            let mut lent: Vec<(Vec<f64>, super::values::Exact)> = members
                .iter()
                .map(|&u| (std::mem::take(&mut self.out[u]), std::mem::take(&mut self.exact[u])))
                .collect();
            let mut jobs: Vec<LevelJob> = Vec::with_capacity(members.len());
            for (u, (((inst, scratch), typed), plan)) in
                self.inst.iter_mut().zip(self.scratch.iter_mut()).zip(self.typed.iter_mut()).zip(&self.reads).enumerate()
            {
                if let Some(m) = members.iter().position(|&v| v == u) {
                    let (out, exact) = std::mem::take(&mut lent[m]);
                    jobs.push(LevelJob { u, inst, scratch, typed, out, exact, plan, result: Ok(()) });
                }
            }
            let (out_all, exact_all) = (&self.out, &self.exact);
            let workers = self.workers.as_mut().expect("propagate_levels runs with the pool");
            workers.run(
                super::parallel::Phase::Propagate,
                &mut jobs,
                |j| j.u,
                |j| {
                    j.result = super::values::set_unit_inputs_from(sys, j.u, j.inst, j.scratch, j.typed, out_all, exact_all)
                        .and_then(|()| {
                            if rereads(j.u, j.plan.defer && !read_all) {
                                super::values::read_point_into(&sys.units[j.u], j.plan, read_all, j.inst, j.typed, &mut j.out, &mut j.exact)
                            } else {
                                Ok(())
                            }
                        });
                },
                |j| j.result = Err(Failure::Call(super::parallel::panicked(&j.inst.name, "the propagation (fmi2SetReal, fmi2GetReal)", t))),
            );
            let back: Vec<(usize, Vec<f64>, super::values::Exact, Result<(), Failure>)> =
                jobs.into_iter().map(|j| (j.u, j.out, j.exact, j.result)).collect();
            for (u, out, exact, result) in back {
                self.out[u] = out;
                self.exact[u] = exact;
                if let Err(f) = result {
                    failed(u, f, &mut first);
                }
            }
        }
        match first {
            Some((_, f)) => Err(f),
            None => Ok(()),
        }
    }

    /// Read the outputs of every unit at `t`; unless `all`, skip the units that
    /// [`Master::propagate_inputs`] reads right after setting their inputs
    /// (`read_after_inputs`).
    pub(super) fn read_outputs(&mut self, t: f64, all: bool) -> Result<(), Failure> {
        let sys = self.sys;
        for u in 0..self.inst.len() {
            self.inst[u].time = t;
            if !all && sys.ordering.read_after_inputs[u] {
                continue;
            }
            self.read_unit(u)?;
        }
        Ok(())
    }

    /// Every output is finite, else the first that is not.
    pub(super) fn check_finite(&self, t: f64) -> Result<(), Failure> {
        for (u, vals) in self.out.iter().enumerate() {
            if let Some(k) = vals.iter().position(|x| !x.is_finite()) {
                let p = &self.sys.units[u];
                return Err(Failure::NonFinite {
                    unit: p.name.clone(),
                    variable: p.output_names[k].clone(),
                    value: vals[k],
                    time: t,
                });
            }
        }
        Ok(())
    }
}
