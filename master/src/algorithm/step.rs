//! One attempt of a macro step `t -> t + h`: the interface-Jacobian hook,
//! the input polynomials, and `fmi2DoStep` of every unit, Jacobi (all units
//! on the values at `t`, serially or on the worker pool of `threads > 1`,
//! [`super::parallel`], with results handled in unit order, so bit-identical
//! to serial) or Gauss-Seidel (units in data-
//! flow order; later units see earlier units' outputs at `t + h` as a linear
//! interpolant).
//!
//! Each connected input gets the extrapolation polynomial of its source
//! output ([`super::extrapolation`]). Units declaring `canInterpolateInputs`
//! receive its first and second time derivatives at `t` through
//! `fmi2SetRealInputDerivatives` and follow the polynomial inside the step;
//! other units get the polynomial's value at the step midpoint `t + h/2` as a
//! constant (one order better than holding the value at `t`). The value at
//! the step end is kept as the prediction the error estimate compares with.
//!
//! A unit that returns early (FMI 3.0 `early_return`) is noted in the
//! [`Attempt`] with the time it stopped at (Gauss-Seidel steps no later unit
//! then); what follows is [`super::execution`]'s.
//!
//! Architecture invariant: one attempt only; never judges the result, never
//! rolls back, never touches the history or the time.

use super::parallel::{panicked, Phase};
use super::{Failure, Master};
use crate::fmi::{CallError, FailStatus, Instance};
use crate::scenario::Kind;

/// How the units took an attempted step.
#[derive(Debug, Default)]
pub(super) struct Attempt {
    /// The first unit that discarded the step (`fmi2Discard`), with its messages.
    pub discarded: Option<(usize, String)>,
    /// A unit that asked to stop (`fmi2Discard` with `fmi2Terminated`): name, messages.
    pub terminate: Option<(String, String)>,
    /// Its index.
    pub terminated_unit: Option<usize>,
    /// The units that returned early (FMI 3.0 `early_return`): index and the
    /// time each stopped at, in the order they stepped.
    pub returned_early: Vec<(usize, f64)>,
}

impl Attempt {
    /// Sort one unit's `fmi2DoStep` result: discard and stop requests and early returns are noted, errors returned.
    fn handle(&mut self, u: usize, r: Result<(), CallError>, inst: &mut Instance) -> Result<(), Failure> {
        match r {
            Ok(()) => {
                if let Some(at) = inst.early_return() {
                    self.returned_early.push((u, at));
                }
                Ok(())
            }
            Err(e) if e.status == FailStatus::Discard => {
                let why = e.messages.join(" | ");
                if inst.terminated() {
                    let why = if why.is_empty() {
                        format!("fmi2DoStep from t = {} s returned fmi2Discard with fmi2Terminated (the unit logged no reason)", e.time)
                    } else {
                        why
                    };
                    self.terminated_unit.get_or_insert(u);
                    self.terminate.get_or_insert((inst.name.clone(), why));
                } else if self.discarded.is_none() {
                    self.discarded = Some((u, why));
                }
                Ok(())
            }
            Err(e) => Err(Failure::Call(e)),
        }
    }
}

/// The outputs whose polynomials an attempt needs: the sources of the
/// continuous inputs and the motion units' outputs feeding a coupling's knowns,
/// each once, in the order first met.
pub(super) fn poly_sources(sys: &crate::system::System) -> Vec<(usize, usize)> {
    let mut sources = Vec::new();
    let inputs = sys.units.iter().flat_map(|p| p.inputs.iter().filter(|i| !i.discrete).map(|i| (i.src_unit, i.src_out)));
    let knowns = sys.couplings.iter().flat_map(|c| c.known_src.iter().map(move |&o| (c.motion_unit, o)));
    for s in inputs.chain(knowns) {
        if !sources.contains(&s) {
            sources.push(s);
        }
    }
    sources
}

/// What setting a unit's step inputs reads ([`Master::set_inputs`]): the
/// history, the coupling Jacobians and the outputs at the step's start, the
/// step. Shared (read only) by the jobs of the worker pool.
struct StepInputs<'a> {
    sys: &'a crate::system::System,
    hist: &'a super::extrapolation::History,
    /// The attempt's polynomials of the sources ([`Master::fill_polys`]).
    polys: &'a [Vec<(f64, f64)>],
    cpl: &'a [crate::coupling::CouplingState],
    /// Per unit and input: its coupled-force partials ([`super::jacobian::force_terms`]).
    force_terms: &'a [Vec<Vec<super::jacobian::ForceTerm>>],
    out: &'a [Vec<f64>],
    time: f64,
    h: f64,
    p_order: usize,
    stepped: &'a [bool],
}

impl StepInputs<'_> {
    /// [`Master::set_inputs`] of unit `u` with its instance and buffers.
    fn set(&self, u: usize, inst: &mut Instance, s: &mut super::Scratch, typed: &mut super::values::TypedScratch) -> Result<(), Failure> {
        let h = self.h;
        let (sys, p) = (self.sys, &self.sys.units[u]);
        if p.inputs.is_empty() {
            return Ok(());
        }
        let mut any_slope = false;
        let mut any_curv = false;
        for (j, i) in p.inputs.iter().enumerate() {
            let y0 = self.hist.newest()[i.src_unit][i.src_out];
            let (c1, c2) = if i.discrete {
                // A discrete signal is held ([`super::values`]).
                (0.0, 0.0)
            } else if i.hold {
                // Coupled force: extrapolated force minus the part the motion unit's
                // linearisation accounts for (crate::coupling); order 0 = zero-order hold.
                Master::coupled_force_poly(sys, self.polys, self.cpl, &self.force_terms[u][j], u, j, self.p_order)
            } else if self.stepped[i.src_unit] {
                // Gauss-Seidel: linear interpolation to the source's new output.
                ((self.out[i.src_unit][i.src_out] - y0) / h, 0.0)
            } else {
                self.polys[i.src_unit][i.src_out]
            };
            any_slope |= c1 != 0.0;
            any_curv |= c2 != 0.0;
            s.c1[j] = c1;
            s.c2[j] = c2;
            s.pred_end[j] = y0 + h * (c1 + h * c2);
            s.values[j] = y0;
        }
        if let Some(j) = (0..p.inputs.len()).find(|&j| !(s.c1[j].is_finite() && s.c2[j].is_finite())) {
            let (what, value) = if s.c1[j].is_finite() { ("curvature", s.c2[j]) } else { ("slope", s.c1[j]) };
            let i = &p.inputs[j];
            let src = &sys.units[i.src_unit];
            return Err(Failure::MasterNonFinite {
                unit: p.name.clone(),
                input: i.name.clone(),
                source_name: format!("{}.{}", src.name, src.output_names[i.src_out]),
                what,
                value,
                time: self.time,
            });
        }
        if !(any_slope || any_curv) {
            return Ok(());
        }
        // Inputs the unit interpolates get their derivatives; the others (every
        // input of a unit that cannot interpolate, and an FMI 3.0 input not
        // declared `intermediateUpdate`) the value at the step's midpoint.
        if p.can_interpolate {
            s.der_vrs.clear();
            s.der_orders.clear();
            s.der_values.clear();
            for (j, &vr) in s.vrs.iter().enumerate() {
                if p.inputs[j].discrete || !p.inputs[j].interpolated {
                    continue;
                }
                s.der_vrs.push(vr);
                s.der_orders.push(1);
                s.der_values.push(s.c1[j]);
                if any_curv {
                    s.der_vrs.push(vr);
                    s.der_orders.push(2);
                    s.der_values.push(2.0 * s.c2[j]);
                }
            }
            if !s.der_vrs.is_empty() {
                inst
                    .set_real_input_derivatives(&s.der_vrs, &s.der_orders, &s.der_values)
                    .map_err(Failure::Call)?;
            }
        }
        let hm = 0.5 * h;
        let mut midpoint = false;
        for (j, i) in p.inputs.iter().enumerate() {
            if !i.interpolated && (s.c1[j] != 0.0 || s.c2[j] != 0.0) {
                s.values[j] += hm * (s.c1[j] + hm * s.c2[j]);
                midpoint = true;
            }
        }
        if midpoint {
            super::values::set_real_inputs_of(p, inst, s, typed)?;
        }
        Ok(())
    }
}

impl Master<'_> {
    /// The attempt's start: every state saved when the run saves them
    /// ([`super::rollback`]), then the interface Jacobians ([`super::jacobian`]).
    /// On the worker pool one round of jobs, one per unit (its save, then its
    /// Jacobians as a force unit); the failure reported is the serial order's
    /// (the saves in unit order, then the couplings in order).
    fn start(&mut self, t: f64) -> Result<(), Failure> {
        let sys = self.sys;
        let save = self.saves_states();
        let merged = self.workers.is_some() && !sys.couplings.is_empty() && super::jacobian::jacobians_independent(sys);
        if !merged {
            self.save_states()?;
            return self.step_start_hook(t);
        }
        struct StartJob<'a> {
            u: usize,
            inst: &'a mut Instance,
            saved: Result<(), CallError>,
            /// This unit's couplings as the force unit: index and state.
            couplings: Vec<(usize, &'a mut crate::coupling::CouplingState)>,
            evaluated: Vec<(usize, Result<(), Failure>)>,
        }
        let mut by_unit: Vec<Vec<(usize, &mut crate::coupling::CouplingState)>> =
            (0..self.inst.len()).map(|_| Vec::new()).collect();
        for (c, st) in self.cpl.iter_mut().enumerate() {
            by_unit[sys.couplings[c].force_unit].push((c, st));
        }
        let mut jobs: Vec<StartJob> = self
            .inst
            .iter_mut()
            .zip(by_unit)
            .enumerate()
            .filter(|(_, (_, cs))| save || !cs.is_empty())
            .map(|(u, (inst, couplings))| StartJob { u, inst, saved: Ok(()), couplings, evaluated: Vec::new() })
            .collect();
        let workers = self.workers.as_mut().expect("merged only with the pool");
        workers.run(
            Phase::Start,
            &mut jobs,
            |j| j.u,
            |j| {
                j.evaluated.clear();
                if save {
                    j.saved = j.inst.save_state(0);
                    if j.saved.is_err() {
                        return;
                    }
                }
                for (c, st) in j.couplings.iter_mut() {
                    let r = super::jacobian::force_jacobian(&sys.couplings[*c], j.inst, st);
                    let failed = r.is_err();
                    j.evaluated.push((*c, r));
                    if failed {
                        // The serial order makes no later call of this unit.
                        break;
                    }
                }
            },
            |j| match (&j.saved, j.couplings.get(j.evaluated.len())) {
                (Ok(()), Some(&(c, _))) => {
                    j.evaluated.push((c, Err(Failure::Call(panicked(&j.inst.name, "fmi2GetDirectionalDerivative", t)))))
                }
                _ => j.saved = Err(panicked(&j.inst.name, "fmi2GetFMUstate", t)),
            },
        );
        let mut evaluated: Vec<Option<Result<(), Failure>>> = vec![None; sys.couplings.len()];
        let mut saved = Ok(());
        for j in jobs {
            if saved.is_ok() {
                saved = j.saved;
            }
            for (c, r) in j.evaluated {
                evaluated[c] = Some(r);
            }
        }
        saved.map_err(Failure::Call)?;
        self.set_coupled_partials(t, &mut evaluated)
    }

    /// The extrapolation polynomials of order `p_order` of every output an
    /// input or a coupling extrapolates, once per attempt (the history does
    /// not change within one; an output feeding several inputs or partials
    /// was extrapolated for each, 250 polynomials an attempt of the inline-4
    /// for about 100 outputs).
    fn fill_polys(&mut self, p_order: usize) {
        for &(u, o) in &self.poly_sources {
            self.polys[u][o] = self.hist.poly(u, o, p_order);
        }
    }

    /// Set the extrapolation polynomials of unit `u`'s inputs for a step of `h`;
    /// `stepped[src]`: source `src` has already taken this step (Gauss-Seidel).
    pub(super) fn set_inputs(
        &mut self,
        u: usize,
        h: f64,
        p_order: usize,
        stepped: &[bool],
    ) -> Result<(), Failure> {
        let at = StepInputs { sys: self.sys, hist: &self.hist, polys: &self.polys, cpl: &self.cpl, force_terms: &self.force_terms, out: &self.out, time: self.time, h, p_order, stepped };
        at.set(u, &mut self.inst[u], &mut self.scratch[u], &mut self.typed[u])
    }

    /// One attempt of a macro step `t -> t + h` by every unit, the states saved
    /// first when the run saves them. `Err`: a unit failed; discard and stop
    /// requests are in the [`Attempt`].
    pub(super) fn attempt(&mut self, t: f64, h: f64) -> Result<Attempt, Failure> {
        let sys = self.sys;
        let p_order = sys.scenario.algorithm.extrapolation as usize;
        let n = sys.units.len();
        // The buffer the master keeps (no allocation per attempt), all false.
        let mut stepped = std::mem::take(&mut self.stepped);
        stepped.clear();
        stepped.resize(n, false);
        let done = self.attempt_with(t, h, p_order, &mut stepped);
        self.stepped = stepped;
        done
    }

    /// [`Master::attempt`] with the buffer `stepped` (all false, one per unit).
    fn attempt_with(&mut self, t: f64, h: f64, p_order: usize, stepped: &mut [bool]) -> Result<Attempt, Failure> {
        let sys = self.sys;
        self.fill_polys(p_order);
        let n = sys.units.len();
        let mut done = Attempt::default();
        match sys.scenario.algorithm.kind {
            Kind::Jacobi => {
                self.start(t)?;
                if let Some(workers) = self.workers.as_mut() {
                    // Every unit's inputs and fmi2DoStep on the pool ([`super::parallel`]),
                    // one job per unit; the results are handled in the serial order
                    // afterwards (every unit's inputs, then every step, in unit order),
                    // so the outcome does not depend on thread timing.
                    struct StepJob<'a> {
                        u: usize,
                        inst: &'a mut Instance,
                        scratch: &'a mut super::Scratch,
                        typed: &'a mut super::values::TypedScratch,
                        inputs: Result<(), Failure>,
                        stepped: Result<(), CallError>,
                    }
                    let at = StepInputs { sys, hist: &self.hist, polys: &self.polys, cpl: &self.cpl, force_terms: &self.force_terms, out: &self.out, time: self.time, h, p_order, stepped: &*stepped };
                    let mut jobs: Vec<StepJob> = self
                        .inst
                        .iter_mut()
                        .zip(self.scratch.iter_mut())
                        .zip(self.typed.iter_mut())
                        .enumerate()
                        .map(|(u, ((inst, scratch), typed))| StepJob { u, inst, scratch, typed, inputs: Ok(()), stepped: Ok(()) })
                        .collect();
                    workers.run(
                        Phase::Step,
                        &mut jobs,
                        |j| j.u,
                        |j| {
                            j.inputs = at.set(j.u, j.inst, j.scratch, j.typed);
                            if j.inputs.is_ok() {
                                j.stepped = j.inst.do_step(t, h);
                            }
                        },
                        |j| j.stepped = Err(panicked(&j.inst.name, "fmi2DoStep", t)),
                    );
                    let mut results = Vec::with_capacity(n);
                    for j in jobs {
                        j.inputs?;
                        results.push(j.stepped);
                    }
                    for (u, r) in results.into_iter().enumerate() {
                        done.handle(u, r, &mut self.inst[u])?;
                    }
                } else {
                    for u in 0..n {
                        self.set_inputs(u, h, p_order, stepped)?;
                    }
                    for u in 0..n {
                        let r = self.inst[u].do_step(t, h);
                        done.handle(u, r, &mut self.inst[u])?;
                    }
                }
            }
            Kind::GaussSeidel => {
                let order = &sys.ordering.gauss_seidel;
                self.start(t)?;
                for &u in order {
                    self.set_inputs(u, h, p_order, stepped)?;
                }
                for (k, &u) in order.iter().enumerate() {
                    if k > 0 {
                        // Inputs from units stepped earlier in this macro step.
                        if sys.units[u].inputs.iter().any(|i| stepped[i.src_unit]) {
                            self.set_inputs(u, h, p_order, stepped)?;
                        }
                    }
                    let r = self.inst[u].do_step(t, h);
                    done.handle(u, r, &mut self.inst[u])?;
                    if done.discarded.is_some() {
                        break;
                    }
                    self.read_unit(u)?;
                    stepped[u] = true;
                    // A unit that returned early did not reach t + h: the later
                    // units would be given outputs of another time (the step is retried).
                    if !done.returned_early.is_empty() {
                        break;
                    }
                }
            }
        }
        Ok(done)
    }
}
