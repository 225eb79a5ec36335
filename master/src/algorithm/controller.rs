//! The step controller: which step to try next, and whether an attempted
//! step is accepted, retried or given up.
//!
//! # PI law
//! PI control (Gustafsson, Lundh, Söderlind, "A PI stepsize control for the
//! numerical solution of ordinary differential equations", BIT 28, 1988;
//! Hairer and Wanner, Solving ODEs II, sec. IV.2, eq. (2.43)) with `k = p + 1`
//! (`p` the extrapolation order):
//! `h_new = h * clamp(safety * err^(-0.7/k) * err_prev^(0.4/k), max_shrink, max_growth)`,
//! after a rejection `h_new = h * max(max_shrink, safety * err^(-1/k))` and no
//! growth on the step after a rejection; the result is clamped to
//! `[min_step, max_step]`.
//!
//! # Integral law (`step_law = "integral"`)
//! The elementary controller (Hairer, Norsett, Wanner, Solving ODEs I, sec.
//! II.4, eq. (4.13)): after an accepted step
//! `h_new = h * clamp(safety * err^(-1/k), max_shrink, max_growth)`, the
//! previous error left out; rejections, the clamps and the rule of no growth
//! after a rejection are the PI law's, and so is the error test (`err <= 1`).
//! It is for steps that grow back after a steep feature, such as the rings'
//! friction reversal at a dead centre: there the error is about `C (h/d)^k`
//! with `d` the distance from the feature, so steps `h = c d` keep the error
//! constant while `d` grows by `1 + c` a step, and each law settles where its
//! growth at that error is `1 + c`. The PI law's growth at a constant error is
//! only `safety * err^(-0.3/k)`: for the inline-4's rings (`C = 5.4`, `k = 3`)
//! it settles at `c = 0.21` (error 0.05, 20 times below the tolerance, 35
//! steps to grow 1000x), the integral law at `c = 0.37` (error 0.28, 22
//! steps) (unit test
//! `away_from_a_steep_feature_the_integral_law_grows_faster_at_the_same_error_test`).
//! The shipped inline-4 takes 12 % fewer attempts with it (4,063 to 3,591 a
//! run); the PI law stays the default, and the E6 scenarios' pinned results
//! were made with it.
//!
//! # Jumps and `min_step`
//! A jump in a coupling signal (a bounce, a stair step, friction changing
//! sign) gives a defect that does not shrink with the step: an error of order
//! `h^k` falls at least `2^k` times when the step is halved, a jump not at all.
//! When a retry with at most half the step does not halve the error, the
//! defect is a jump, and with `on_jump = "restart"` (the default) the retry is
//! accepted as the step that carries the jump (marked `jump`: the caller
//! counts it and restarts the extrapolation history after it, so no
//! polynomial spans the jump) and the next step is the controller's step
//! from before the rejections. A smaller step would not make the jump smaller;
//! where it lies within the accepted step is resolved to that step's length.
//! With `on_jump = "min_step"` the controller instead goes to `min_step`
//! directly and steps over the jump there. At `min_step` a failing error test
//! accepts the step, marked `forced` (the caller warns and counts it), or
//! gives up with `on_min_step = "fail"`. A unit's `fmi2Discard` halves the
//! step.
//!
//! # The start
//! Until the history holds `p + 1` points the extrapolation runs at a lower
//! order (order 0 from one point, 1 from two), and so does its error estimate
//! (`h^(q+1)` for order `q`, [`Controller::use_order`]). The first steps are
//! tested at that order like any other: a `step` far too large is rejected and
//! shrunk by the PI law, and the order rises as the history fills. At the
//! start no rejection is taken for a jump: at order 0 a signal that starts at
//! zero has the relative error `1 / rtol` whatever the step until `atol`
//! dominates, which is flat in the step like a jump. (Before,
//! the first `p` steps were accepted untested, whatever their error.)
//!
//! # Progress
//! Every attempt either is accepted (time moves on by at least `min_step`) or
//! is retried with a strictly shorter step: a PI rejection shrinks by at
//! least `safety` (0.9), a bisection halves, a discard halves, and a retry is
//! never stretched onto a forced point beyond the step asked for. At most
//! `max_rejections` consecutive rejections (error test, bisections of a jump,
//! discards) are made at one point; then the run fails
//! ([`GiveUp::TooManyRejections`], exit 1, naming the time, the last step and
//! the connection with the largest defect). At `min_step` a failing test is
//! accepted as forced (counted and warned) or fails (`on_min_step = "fail"`).
//! So no error sequence makes the controller loop (unit test
//! `no_error_sequence_makes_the_controller_loop`).
//!
//! # Forced points
//! Steps are shortened to land exactly on a forced point (an output point, the
//! stop time); a step within 1 % of it is stretched onto it, and a step that
//! would leave a sliver is replaced by two equal steps. A step shortened this
//! way says little about the controller's own step: its error is scaled to
//! that step with the asymptotic model `err ~ h^k` and the next step grows
//! from the controller's own step, not from the shortened one.
//!
//! Fixed steps end on the grid `start + n * step` (no drift from summing);
//! prescribed steps (reproducing a run) are taken as given.
//!
//! Architecture invariant: pure; no FMU, no clock, no observer. It sees only
//! times, steps and error estimates.

use crate::scenario::{AlgorithmConfig, ErrorControl, OnJump, StepLaw};

/// How step sizes are chosen.
#[derive(Clone, Debug)]
pub enum StepMode {
    /// Constant step size, s, on a grid from the start time (no error estimate).
    Fixed(f64),
    /// Adaptive steps by the error estimate and the PI controller, with these settings.
    Controlled(ErrorControl),
    /// Take exactly these steps (then continue with the last one); for
    /// reproducing a controlled run without rejections. `jumps`: the indices
    /// of the accepted steps that carried a jump (`on_jump = "restart"`), whose
    /// extrapolation restart is replayed too.
    Prescribed {
        /// The accepted steps, s.
        steps: Vec<f64>,
        /// Indices into `steps` of the steps that carried a jump.
        jumps: Vec<usize>,
    },
}

/// The next step to attempt from `t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proposal {
    /// Step size (s).
    pub h: f64,
    /// Where the step ends: the forced point when it lands there, the fixed
    /// grid point with fixed steps, else `t + h`.
    pub end: f64,
    /// The step ends on the forced point.
    pub lands: bool,
    /// The step was shortened for the forced point (landing on it, or the
    /// first of two equal steps before it).
    pub shortened: bool,
}

/// The decision on an attempted step after its error estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Verdict {
    /// Accept. `forced`: the error test failed at `min_step` and the step is
    /// stepped over (`on_min_step = "accept"`); `jump`: the step carries a
    /// jump of a coupling signal (`on_jump = "restart"`).
    Accept {
        /// The step is accepted although its error test failed (at `min_step`).
        forced: bool,
        /// The step is accepted although its error test failed, because its
        /// defect is a jump (it did not fall when the step was at least halved).
        jump: bool,
    },
    /// Reject; retry from the saved state with step `next`.
    Retry {
        /// Step size of the retry, s.
        next: f64,
    },
    /// Reject; no retry is possible.
    GiveUp(GiveUp),
}

/// Why the controller cannot retry a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GiveUp {
    /// The error test failed at `min_step` (`on_min_step = "fail"`), or a unit
    /// discarded a step of `min_step`.
    AtMinStep,
    /// More than `max_rejections` consecutive rejections (this many).
    TooManyRejections(u32),
}

/// Step-size state of a run.
#[derive(Clone, Debug)]
pub struct Controller {
    mode: StepMode,
    /// Start of the fixed-step grid.
    t0: f64,
    min_step: f64,
    max_step: f64,
    /// Order of the error estimate of the configured extrapolation: its order + 1.
    k_full: f64,
    /// Order of the error estimate of the attempt being judged: the order the
    /// extrapolation actually ran at + 1 (lower than `k_full` at the start,
    /// while the history is short; see [`Controller::use_order`]).
    k: f64,
    /// The controller's own step (before any shortening for a forced point).
    h: f64,
    /// Error of the last accepted tested step (1 before the first).
    err_prev: f64,
    /// The last attempt was rejected (no growth on the next accepted step).
    last_rejected: bool,
    /// Step and error of the last rejection by the error test, since the last accepted step.
    last_reject: Option<(f64, f64)>,
    /// `on_jump = "restart"`: end, step and error of the first rejected step
    /// whose end the accepted steps have not yet passed (a jump it holds lies ahead).
    suspect: Option<(f64, f64, f64)>,
    /// `on_jump = "restart"`: a jump is being located by bisection; the end
    /// of the interval known to hold it, s.
    locating: Option<f64>,
    /// The controller's step before the first of the current run of rejections.
    before_rejections: f64,
    /// Consecutive rejections (error test or discard).
    consecutive: u32,
    /// Accepted steps (the index into prescribed steps).
    accepted: usize,
    /// The retry of an attempt a unit returned early from ends exactly here.
    early_end: Option<f64>,
    /// Fixed steps: the grid point the attempt cut short by an early return
    /// aimed at, where the steps go on to from the early point.
    resume: Option<f64>,
    /// Consecutive retries after early returns at one point.
    early_retries: u32,
}

/// Consecutive early-return retries at one point before the run fails: each
/// retry ends where a unit stopped, strictly before the attempt it replaces,
/// so this bounds a unit that keeps stopping sooner (as `max_rejections`, 30 by default, bounds rejections).
const MAX_EARLY_RETURNS: u32 = 30;

/// The scalar settings of [`ErrorControl`] the verdict needs (copied, so
/// judging borrows nothing).
#[derive(Clone, Copy)]
struct Limits {
    on_jump: OnJump,
    accept_at_min_step: bool,
    safety: f64,
    max_growth: f64,
    max_shrink: f64,
    max_rejections: u32,
    jump_resolution: f64,
    step_law: StepLaw,
}

impl Limits {
    fn of(c: &ErrorControl) -> Limits {
        Limits {
            on_jump: c.on_jump,
            accept_at_min_step: c.accept_at_min_step,
            safety: c.safety,
            max_growth: c.max_growth,
            max_shrink: c.max_shrink,
            max_rejections: c.max_rejections,
            jump_resolution: c.jump_resolution,
            step_law: c.step_law,
        }
    }
}

/// `h` is at `min_step` (within rounding).
fn at_min_step(h: f64, min_step: f64) -> bool {
    h <= min_step * (1.0 + 1e-12)
}

impl Controller {
    /// A controller for `mode` with the limits of `alg`, starting at `t0`.
    pub fn new(mode: StepMode, alg: &AlgorithmConfig, t0: f64) -> Controller {
        let h = match &mode {
            StepMode::Fixed(h) => *h,
            StepMode::Controlled(_) => alg.step,
            StepMode::Prescribed { steps, .. } => steps.first().copied().unwrap_or(alg.step),
        };
        Controller {
            mode,
            t0,
            min_step: alg.min_step,
            max_step: alg.max_step,
            k_full: alg.extrapolation as f64 + 1.0,
            k: alg.extrapolation as f64 + 1.0,
            h,
            err_prev: 1.0,
            last_rejected: false,
            last_reject: None,
            before_rejections: h,
            suspect: None,
            locating: None,
            consecutive: 0,
            accepted: 0,
            early_end: None,
            resume: None,
            early_retries: 0,
        }
    }

    /// The error control, when steps are controlled.
    pub fn control(&self) -> Option<&ErrorControl> {
        match &self.mode {
            StepMode::Controlled(c) => Some(c),
            _ => None,
        }
    }

    /// The controller's own next step (before shortening for forced points).
    pub fn step(&self) -> f64 {
        self.h
    }

    /// The extrapolation order the attempt about to be judged ran at (at most
    /// the configured one): the error estimate of an order-`q` extrapolation
    /// is of order `h^(q+1)`, and the PI law and the jump test use that order.
    /// At the start the history holds fewer than `p + 1` points and the
    /// extrapolation runs at order 0, then 1, ...: the first steps are tested
    /// like any other, at the order they actually have.
    pub fn use_order(&mut self, q: usize) {
        self.k = (q as f64 + 1.0).min(self.k_full);
    }

    /// The step to attempt from `t` with the next forced point at `forced`
    /// (`f64::INFINITY` for none).
    pub fn propose(&mut self, t: f64, forced: f64) -> Proposal {
        // The retry after an early return ends where the unit stopped (before
        // `forced`: it lay inside the attempt, which ended at `forced` at the latest).
        if let Some(end) = self.early_end.take().filter(|&end| end > t) {
            return Proposal { h: end - t, end, lands: false, shortened: true };
        }
        if let StepMode::Prescribed { steps, .. } = &self.mode {
            if let Some(&h) = steps.get(self.accepted) {
                self.h = h;
            }
        }
        let mut h = self.h.min(self.max_step);
        let mut lands = false;
        let prescribed = matches!(self.mode, StepMode::Prescribed { .. });
        // Fixed steps end on the grid t0 + k h (no drift from summing h).
        let mut grid_target = None;
        if let StepMode::Fixed(hf) = self.mode {
            // After a step cut short by an early return, on to the grid point it aimed at.
            let target = match self.resume.take().filter(|&r| r > t) {
                Some(r) => {
                    self.resume = Some(r);
                    r
                }
                None => self.t0 + (((t - self.t0) / hf).round() + 1.0) * hf,
            };
            h = target - t;
            grid_target = Some(target);
        }
        let mut shortened = false;
        // A retry is never longer than the step the rejection asked for: stretching
        // it onto a forced point could undo the shrink (a retry of 0.001 s stretched
        // back to the 0.00101 s just rejected, forever).
        // (Within rounding, 1e-12 as in `at_min_step`, it still lands: no sliver of an ulp.)
        let stretch = if self.consecutive > 0 { 1.0 + 1e-12 } else { 1.01 };
        if forced.is_finite() && !prescribed {
            if t + h * stretch >= forced {
                h = forced - t;
                lands = true;
                shortened = true;
            } else if grid_target.is_none() && t + 1.5 * h > forced {
                // Two equal steps instead of a full one and a sliver.
                h = 0.5 * (forced - t);
                shortened = true;
            }
        }
        if prescribed && forced.is_finite() && (t + h - forced).abs() <= 1e-9 * h {
            lands = true;
        }
        let end = match (lands, grid_target) {
            (true, _) => forced,
            (false, Some(target)) => target,
            (false, None) => t + h,
        };
        Proposal {
            h,
            end,
            lands,
            shortened,
        }
    }

    /// Judge the attempted step `p` by its weighted error `error` (`None`:
    /// no estimate, e.g. fixed steps without a tolerance). `may_reject` is false when the step
    /// must be kept anyway (a unit asked to stop after it). Only controlled
    /// steps are ever rejected.
    pub fn judge(&mut self, p: &Proposal, error: Option<f64>, may_reject: bool) -> Verdict {
        let (c, e) = match (&self.mode, error) {
            (StepMode::Controlled(c), Some(e)) => (Limits::of(c), e),
            (StepMode::Prescribed { jumps, .. }, _) => {
                let jump = jumps.contains(&self.accepted);
                self.accept_untested();
                return Verdict::Accept { forced: false, jump };
            }
            _ => {
                self.accept_untested();
                return Verdict::Accept { forced: false, jump: false };
            }
        };
        let (k, h) = (self.k, p.h);
        let at_min = at_min_step(h, self.min_step);
        let step_over = at_min && c.accept_at_min_step;
        let forced = step_over && e > 1.0;
        if e > 1.0 && may_reject && !step_over {
            // (Steps that pass while a jump is suspected or located do not renew it.)
            if self.consecutive == 0 && self.suspect.is_none() && self.locating.is_none() {
                self.before_rejections = self.h;
            }
            // At the start (order below the configured one) a flat error is no
            // jump: a signal starting at zero has the relative error 1 / rtol at
            // order 0 whatever the step, until atol dominates; shrink by the PI law.
            let start = self.k < self.k_full;
            if c.on_jump == OnJump::Restart && !start {
                if let Some(v) = self.jump_rejected(p, e, c.jump_resolution, c.max_rejections) {
                    return v;
                }
            }
            self.consecutive += 1;
            if at_min {
                return Verdict::GiveUp(GiveUp::AtMinStep);
            }
            if self.consecutive > c.max_rejections {
                return Verdict::GiveUp(GiveUp::TooManyRejections(self.consecutive));
            }
            let fac = (c.safety * e.powf(-1.0 / k)).max(c.max_shrink);
            self.h = (h * fac).max(self.min_step);
            // on_jump = "min_step": the step shrank at least 2x but the error did
            // not halve: not an error of order h^k but a jump; go to min_step directly.
            if let Some((h0, e0)) = self.last_reject {
                if c.on_jump == OnJump::MinStep && c.accept_at_min_step && !start && h <= 0.5 * h0 && e >= 0.5 * e0 {
                    self.h = self.min_step;
                }
            }
            self.last_reject = Some((h, e));
            self.last_rejected = true;
            return Verdict::Retry { next: self.h };
        }
        // A step shortened for a forced point says little about the controller's
        // own step `self.h`: scale its error to `self.h` with `err ~ h^k` and grow
        // from `self.h`. (Growing from the shortened step instead caps the steps
        // below an output interval I at I/2: each half step grows to just under
        // I, which is split again.)
        let (base, e_eff) = if p.shortened && h < self.h {
            (self.h, (e * (self.h / h).powf(k)).max(1e-10))
        } else {
            (h, e.max(1e-10))
        };
        let mut fac = match c.step_law {
            StepLaw::Pi => c.safety * e_eff.powf(-0.7 / k) * self.err_prev.powf(0.4 / k),
            StepLaw::Integral => c.safety * e_eff.powf(-1.0 / k),
        };
        fac = fac.clamp(c.max_shrink, c.max_growth);
        if self.last_rejected {
            fac = fac.min(1.0);
        }
        self.h = (base * fac).clamp(self.min_step, self.max_step);
        self.err_prev = e_eff;
        self.accept_untested();
        if c.on_jump == OnJump::Restart {
            self.jump_passed(p, c.jump_resolution);
        }
        Verdict::Accept { forced, jump: false }
    }

    /// `on_jump = "restart"`, a rejected step `p` with error `e`: the verdict
    /// when the defect is a jump (locate it further, or accept the step that
    /// carries it), `None` for an ordinary rejection.
    ///
    /// A jump shows as a defect that does not fall when the step is at least
    /// halved within the rejected step, and is located by bisection: steps
    /// that end before it pass, steps that hold it fail. It is accepted once
    /// the failing step is at most `resolution` long. An error that is flat
    /// in the step for another reason, such as a stiff transient much faster
    /// than the step, looks the same and is taken for a jump too;
    /// `on_jump = "min_step"` steps over such defects at `min_step` instead.
    fn jump_rejected(&mut self, p: &Proposal, e: f64, resolution: f64, max_rejections: u32) -> Option<Verdict> {
        let h = p.h;
        let inside = |end0: f64| p.end <= end0 + 4.0 * f64::EPSILON * end0.abs();
        let reference = self.suspect.filter(|s| inside(s.0));
        let located = match (self.locating, reference) {
            (Some(end), _) if inside(end) => true,
            // The step shrank at least 2x within the rejected one, but the error did not halve.
            (None, Some((_, h0, e0))) => h <= 0.5 * h0 && e >= 0.5 * e0,
            _ => false,
        };
        if !located {
            self.locating = None;
            // The reference is the first rejection of the interval, renewed
            // when the error fell as an error of order h^k does.
            match reference {
                Some((_, h0, e0)) if h > 0.5 * h0 || e >= 0.5 * e0 => {}
                _ => self.suspect = Some((p.end, h, e)),
            }
            return None;
        }
        let resolution = resolution.max(self.min_step);
        if h <= resolution * (1.0 + 1e-9) || at_min_step(h, self.min_step) {
            self.locating = None;
            self.suspect = None;
            // Located: accept the step that carries it; resume from the step before the rejections.
            self.h = self.before_rejections.clamp(self.min_step, self.max_step);
            self.err_prev = 1.0;
            self.accept_untested();
            return Some(Verdict::Accept { forced: false, jump: true });
        }
        // Bisect: the jump lies within this step. Bisections count as rejections.
        self.locating = Some(self.locating.map_or(p.end, |end| end.min(p.end)));
        self.consecutive += 1;
        if self.consecutive > max_rejections {
            return Some(Verdict::GiveUp(GiveUp::TooManyRejections(self.consecutive)));
        }
        self.h = (0.5 * h).max(resolution);
        self.last_rejected = true;
        Some(Verdict::Retry { next: self.h })
    }

    /// `on_jump = "restart"`, an accepted step `p`: while a jump is being
    /// located, the next step bisects what is left of the interval holding it;
    /// a suspicion ends once the steps have passed the rejected step's end.
    fn jump_passed(&mut self, p: &Proposal, resolution: f64) {
        if let Some(end) = self.locating {
            let resolution = resolution.max(self.min_step);
            let rest = end - p.end;
            if rest > 0.5 * resolution {
                self.h = (0.5 * rest).max(resolution).min(rest);
                self.last_rejected = true;
            } else {
                self.locating = None;
                self.h = self.before_rejections;
            }
        }
        if self.suspect.is_some_and(|(end0, _, _)| p.end >= end0) {
            self.suspect = None;
        }
    }

    /// Whether a step can be retried at all: only controlled steps roll back.
    pub fn rolls_back(&self) -> bool {
        self.control().is_some()
    }

    /// A unit discarded the attempted step `h` (`fmi2Discard`) of a run that
    /// [rolls back](Controller::rolls_back): the step to retry with (half of
    /// `h`), or why not.
    pub fn discarded(&mut self, h: f64) -> Result<f64, GiveUp> {
        if self.consecutive == 0 {
            self.before_rejections = self.h;
        }
        self.consecutive += 1;
        let max_rejections = self.control().map_or(0, |c| c.max_rejections);
        if self.consecutive > max_rejections {
            return Err(GiveUp::TooManyRejections(self.consecutive));
        }
        if at_min_step(h, self.min_step) {
            return Err(GiveUp::AtMinStep);
        }
        self.h = (0.5 * h).max(self.min_step);
        self.last_rejected = true;
        Ok(self.h)
    }

    /// A unit returned early at `at` from the attempt `p` (`p.end - p.h < at <
    /// p.end`) and the attempt was rolled back: the retry ends exactly at `at`,
    /// a communication point for every unit (it is no rejection by the error
    /// test: the controller's own step stays). `Err(retries)` after more than
    /// [`MAX_EARLY_RETURNS`] such retries in a row.
    pub fn returned_early(&mut self, p: &Proposal, at: f64) -> Result<(), u32> {
        self.early_retries += 1;
        if self.early_retries > MAX_EARLY_RETURNS {
            return Err(self.early_retries);
        }
        self.early_end = Some(at);
        self.note_cut(p);
        Ok(())
    }

    /// Every unit returned early at `at` from the attempt `p` from `t`, so the
    /// attempt is kept as a step to `at`: the proposal it amounts to (shortened,
    /// so that its error is judged against the controller's own step).
    pub fn cut_short(&mut self, p: &Proposal, t: f64, at: f64) -> Proposal {
        self.note_cut(p);
        Proposal { h: at - t, end: at, lands: false, shortened: true }
    }

    /// Fixed steps go on to the grid point of the attempt `p` that was cut
    /// short (the first of a series of cuts at one point: a retry's end is no grid point).
    fn note_cut(&mut self, p: &Proposal) {
        if matches!(self.mode, StepMode::Fixed(_)) && self.resume.is_none_or(|r| r < p.end) {
            self.resume = Some(p.end);
        }
    }

    /// Bookkeeping of an accepted step, whatever its step size rule.
    fn accept_untested(&mut self) {
        self.early_retries = 0;
        self.last_reject = None;
        self.consecutive = 0;
        self.last_rejected = false;
        self.accepted += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Norm;

    /// Error control with the scenario defaults (safety 0.9, growth 2, shrink 0.2).
    pub(super) fn control(accept_at_min_step: bool) -> ErrorControl {
        ErrorControl {
            rtol: 1e-3,
            atol: 1e-6,
            atol_for: Vec::new(),
            norm: Norm::Rms,
            safety: 0.9,
            max_growth: 2.0,
            max_shrink: 0.2,
            max_rejections: 30,
            accept_at_min_step,
            on_jump: OnJump::MinStep,
            jump_resolution: 1e-3,
            step_law: StepLaw::Pi,
        }
    }

    /// Linear extrapolation (`k = 2`), initial step 0.01 s, min_step 1e-6 s.
    fn alg() -> AlgorithmConfig {
        AlgorithmConfig {
            extrapolation: 1,
            step: 0.01,
            min_step: 1e-6,
            ..AlgorithmConfig::default()
        }
    }

    fn controlled(accept_at_min_step: bool) -> Controller {
        Controller::new(StepMode::Controlled(control(accept_at_min_step)), &alg(), 0.0)
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-14 * b.abs()
    }

    #[test]
    fn pi_law_grows_by_the_error_ratio_and_remembers_the_last_error() {
        let mut c = controlled(true);
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!((p.h, p.end, p.lands, p.shortened), (0.01, 0.01, false, false));
        // First step, err_prev = 1, k = 2: fac = 0.9 * 0.25^(-0.35) = 0.9 * 2^0.7 (about 1.46).
        assert_eq!(c.judge(&p, Some(0.25), true), Verdict::Accept { forced: false, jump: false });
        let h1 = 0.01 * 0.9 * 2f64.powf(0.7);
        assert!(close(c.step(), h1), "{} vs {h1}", c.step());
        // Second step, err = 0.5 after 0.25: fac = 0.9 * 0.5^(-0.35) * 0.25^(0.2)
        // = 0.9 * 2^0.35 * 2^-0.4 = 0.9 * 2^-0.05: the small previous error damps the growth.
        let p = c.propose(p.end, f64::INFINITY);
        assert!(close(p.h, h1));
        c.judge(&p, Some(0.5), true);
        assert!(close(c.step(), h1 * 0.9 * 2f64.powf(-0.05)));
    }

    #[test]
    fn growth_and_shrink_are_clamped() {
        // A tiny error would grow 0.9 * (1e-8)^(-0.35) = 0.9 * 10^2.8, about 570x: max_growth 2.
        let mut c = controlled(true);
        let p = c.propose(0.0, f64::INFINITY);
        c.judge(&p, Some(1e-8), true);
        assert_eq!(c.step(), 0.02);
        // A rejection with err = 100 would shrink by 0.9 * 100^(-1/2) = 0.09: max_shrink 0.2.
        let p = c.propose(0.02, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(100.0), true), Verdict::Retry { next: 0.2 * 0.02 });
        // With err = 4 the rejection factor 0.9 * 4^(-1/2) = 0.45 is inside the limits.
        let mut c = controlled(true);
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(4.0), true), Verdict::Retry { next: 0.45 * 0.01 });
        // The step after a rejection does not grow, however small its error.
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(p.h, 0.45 * 0.01);
        c.judge(&p, Some(1e-8), true);
        assert_eq!(c.step(), 0.45 * 0.01);
        // max_step caps the growth (and the proposal).
        let mut a = alg();
        a.max_step = 0.015;
        let mut c = Controller::new(StepMode::Controlled(control(true)), &a, 0.0);
        let p = c.propose(0.0, f64::INFINITY);
        c.judge(&p, Some(1e-8), true);
        assert_eq!(c.step(), 0.015);
        // min_step bounds the shrink: 0.2 * 0.01 = 2e-3 < min_step 5e-3.
        let mut a = alg();
        a.min_step = 5e-3;
        let mut c = Controller::new(StepMode::Controlled(control(true)), &a, 0.0);
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(100.0), true), Verdict::Retry { next: 5e-3 });
    }

    #[test]
    fn at_min_step_a_failing_test_is_accepted_or_fails_per_on_min_step() {
        let mut a = alg();
        a.step = 1e-6; // = min_step
        for (accept, verdict) in [
            (true, Verdict::Accept { forced: true, jump: false }),
            (false, Verdict::GiveUp(GiveUp::AtMinStep)),
        ] {
            let mut c = Controller::new(StepMode::Controlled(control(accept)), &a, 0.0);
            let p = c.propose(0.0, f64::INFINITY);
            assert_eq!(c.judge(&p, Some(3.0), true), verdict, "accept_at_min_step = {accept}");
        }
        // A passing test at min_step is a plain accept.
        let mut c = Controller::new(StepMode::Controlled(control(true)), &a, 0.0);
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(0.5), true), Verdict::Accept { forced: false, jump: false });
    }

    #[test]
    fn a_jump_goes_to_min_step_when_halving_does_not_halve_the_error() {
        let mut c = controlled(true);
        // err = 100 at 0.01: retry at 0.002 (max_shrink); err still 80 there
        // (>= half of 100 at a step <= half): a jump, go to min_step.
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(100.0), true), Verdict::Retry { next: 0.2 * 0.01 });
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(80.0), true), Verdict::Retry { next: 1e-6 });
        // With on_min_step = "fail" the same sequence shrinks normally: 0.2 * 0.002.
        let mut c = controlled(false);
        let p = c.propose(0.0, f64::INFINITY);
        c.judge(&p, Some(100.0), true);
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(80.0), true), Verdict::Retry { next: 0.2 * (0.2 * 0.01) });
    }

    #[test]
    fn a_jump_is_located_by_bisection_and_accepted_with_on_jump_restart() {
        let mut ec = control(true);
        ec.on_jump = OnJump::Restart;
        ec.jump_resolution = 1e-3;
        let mut c = Controller::new(StepMode::Controlled(ec), &alg(), 0.0);
        // err = 100 at 0.01 (PI shrink 0.2): retry 0.002.
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(100.0), true), Verdict::Retry { next: 0.2 * 0.01 });
        // err 80 at 0.002 <= 0.01 / 2, within [0, 0.01]: not an error of order h^2
        // (that would have fallen 25x) but a jump; 0.002 > jump_resolution: bisect.
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(80.0), true), Verdict::Retry { next: 0.001 });
        // [0, 0.001] passes: the jump lies in (0.001, 0.002]; the next step bisects that.
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(p.h, 0.001);
        assert_eq!(c.judge(&p, Some(0.1), true), Verdict::Accept { forced: false, jump: false });
        let p = c.propose(0.001, f64::INFINITY);
        assert!((p.h - 0.001).abs() < 1e-15, "{}", p.h);
        // It fails with the jump at the resolution: accepted as the step that carries it,
        // and the controller resumes from its step before the rejections.
        assert_eq!(c.judge(&p, Some(80.0), true), Verdict::Accept { forced: false, jump: true });
        assert_eq!(c.step(), 0.01);
        // An error that falls as h^2 when the step is halved is no jump: plain PI shrink.
        let mut ec = control(true);
        ec.on_jump = OnJump::Restart;
        let mut c = Controller::new(StepMode::Controlled(ec), &alg(), 0.0);
        let p = c.propose(0.0, f64::INFINITY);
        c.judge(&p, Some(100.0), true);
        let p = c.propose(0.0, f64::INFINITY);
        // 100 * (0.2)^2 = 4: retry with 0.9 * 4^(-1/2) = 0.45 of 0.002.
        assert_eq!(c.judge(&p, Some(4.0), true), Verdict::Retry { next: 0.45 * 0.002 });
    }

    #[test]
    fn a_step_that_must_be_kept_is_not_rejected() {
        // A unit asked to stop: the step is kept even with err > 1; the next
        // step shrinks by the PI law, 0.9 * 4^(-0.35) = 0.9 * 2^-0.7.
        let mut c = controlled(true);
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(4.0), false), Verdict::Accept { forced: false, jump: false });
        assert!(close(c.step(), 0.01 * 0.9 * 2f64.powf(-0.7)));
    }

    #[test]
    fn too_many_consecutive_rejections_give_up() {
        let mut ec = control(true);
        ec.max_rejections = 2;
        let mut c = Controller::new(StepMode::Controlled(ec), &alg(), 0.0);
        let mut verdicts = Vec::new();
        for _ in 0..3 {
            let p = c.propose(0.0, f64::INFINITY);
            verdicts.push(c.judge(&p, Some(1.5), true));
        }
        assert!(matches!(verdicts[0], Verdict::Retry { .. }));
        assert!(matches!(verdicts[1], Verdict::Retry { .. }));
        assert_eq!(verdicts[2], Verdict::GiveUp(GiveUp::TooManyRejections(3)));
    }

    #[test]
    fn a_discarded_step_is_halved_or_given_up() {
        let mut c = controlled(true);
        assert!(c.rolls_back());
        assert_eq!(c.discarded(0.01), Ok(0.005));
        assert_eq!(c.discarded(1e-6), Err(GiveUp::AtMinStep));
        // Discards count as consecutive rejections: the 31st of max_rejections = 30 gives up.
        let mut c = controlled(true);
        for _ in 0..30 {
            assert!(c.discarded(0.01).is_ok());
        }
        assert_eq!(c.discarded(0.01), Err(GiveUp::TooManyRejections(31)));
        // Fixed and prescribed steps cannot roll back.
        assert!(!Controller::new(StepMode::Fixed(0.01), &alg(), 0.0).rolls_back());
        assert!(!Controller::new(StepMode::Prescribed { steps: vec![0.01], jumps: vec![] }, &alg(), 0.0).rolls_back());
    }

    #[test]
    fn an_early_return_is_retried_to_its_time_and_fixed_steps_go_on_to_the_grid() {
        // Fixed steps of 0.01 s: the step from 0.45 aims at 46 * 0.01 (fmpy's
        // next output point start + (n + 1) interval); a unit stops at 0.4565,
        // past the middle of the interval (so rounding 45.65 would aim at 0.47).
        let mut c = Controller::new(StepMode::Fixed(0.01), &alg(), 0.0);
        let t = 45.0 * 0.01;
        let p = c.propose(t, f64::INFINITY);
        assert_eq!(p.end, 46.0 * 0.01);
        let at = 0.4565;
        assert_eq!(c.returned_early(&p, at), Ok(()));
        // The retry ends exactly where the unit stopped, shortened (no grid point).
        let retry = c.propose(t, f64::INFINITY);
        assert_eq!((retry.h, retry.end, retry.lands, retry.shortened), (at - t, at, false, true));
        assert_eq!(c.judge(&retry, None, true), Verdict::Accept { forced: false, jump: false });
        // On to the grid point the cut step aimed at, then the grid as before.
        let next = c.propose(at, f64::INFINITY);
        assert_eq!((next.h, next.end), (46.0 * 0.01 - at, 46.0 * 0.01));
        c.judge(&next, None, true);
        assert_eq!(c.propose(next.end, f64::INFINITY).end, 47.0 * 0.01);
        // Every unit stopped at `at` (a unit alone): the attempt is kept as the step to `at`.
        let mut c = Controller::new(StepMode::Fixed(0.01), &alg(), 0.0);
        let p = c.propose(t, f64::INFINITY);
        let kept = c.cut_short(&p, t, at);
        assert_eq!((kept.h, kept.end, kept.lands, kept.shortened), (at - t, at, false, true));
        c.judge(&kept, None, true);
        assert_eq!(c.propose(at, f64::INFINITY).end, 46.0 * 0.01);
        // A unit that keeps stopping ever earlier: at most 30 retries at one point.
        let mut c = Controller::new(StepMode::Fixed(0.01), &alg(), 0.0);
        for k in 0..30 {
            let p = c.propose(0.0, f64::INFINITY);
            assert_eq!(c.returned_early(&p, p.h / 2.0), Ok(()), "retry {k}");
        }
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.returned_early(&p, p.h / 2.0), Err(31));
    }

    #[test]
    fn a_controlled_step_cut_by_an_early_return_keeps_the_controllers_step() {
        // The cut step (0.004 of the controller's 0.01, k = 2) with error 0.01 is
        // judged as err ~ h^k scaled to 0.01: 0.01 * (0.01 / 0.004)^2 = 0.0625;
        // the step grows from 0.01 by 0.9 * 0.0625^(-0.35) = 0.9 * 2^1.4 (about 2.38, clamped to 2).
        let mut c = controlled(true);
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.returned_early(&p, 0.004), Ok(()));
        let retry = c.propose(0.0, f64::INFINITY);
        assert_eq!((retry.h, retry.end), (0.004, 0.004));
        assert_eq!(c.judge(&retry, Some(0.01), true), Verdict::Accept { forced: false, jump: false });
        assert_eq!(c.step(), 0.02);
    }

    #[test]
    fn a_step_shortened_for_an_output_point_grows_from_the_controllers_step() {
        // Regression: growing from the half step capped the steps at half the
        // output interval (tests/oscillator.rs, an_output_interval_does_not_cap_...).
        let mut a = alg();
        a.step = 0.04;
        let mut c = Controller::new(StepMode::Controlled(control(true)), &a, 0.0);
        // Output point at 0.05: 0.04 would leave a sliver of 0.01 (0 + 1.5 * 0.04 > 0.05),
        // so two equal steps of 0.025.
        let p = c.propose(0.0, 0.05);
        assert_eq!((p.h, p.lands, p.shortened), (0.025, false, true));
        // Its error scaled to the controller's step: e_eff = e (0.04 / 0.025)^2 = 2.56 e;
        // with e = 0.25 / 2.56, e_eff = 0.25 and the controller's step grows by 0.9 * 2^0.7.
        c.judge(&p, Some(0.25 / 2.56), true);
        let grown = 0.04 * 0.9 * 2f64.powf(0.7);
        assert!((c.step() - grown).abs() < 1e-12 * grown, "{} vs {grown}", c.step());
        // (From the half step it would have been 0.025 * 0.9 * 2^0.7, below 0.04.)
        // The rest to the output point, 0.025, is within reach: land on it.
        let p = c.propose(0.025, 0.05);
        assert_eq!((p.h, p.end, p.lands), (0.05 - 0.025, 0.05, true));
        // A step within 1 % of a forced point is stretched onto it: 0.0496 -> 0.05.
        let mut a = alg();
        a.step = 0.0496;
        let mut c = Controller::new(StepMode::Controlled(control(true)), &a, 0.0);
        let p = c.propose(0.0, 0.05);
        assert_eq!((p.h, p.end, p.lands, p.shortened), (0.05, 0.05, true, true));
        // A stretched step is longer than the controller's: it grows from itself.
        c.judge(&p, Some(0.25), true);
        assert!(close(c.step(), 0.05 * 0.9 * 2f64.powf(0.7)));
    }

    #[test]
    fn fixed_steps_follow_the_grid_and_prescribed_steps_are_taken_as_given() {
        // Fixed 0.1 from t0 = 1: from 1.3000000000000003 (a sum with rounding)
        // the step ends on the grid point 1.4, not at t + 0.1.
        let mut f = Controller::new(StepMode::Fixed(0.1), &alg(), 1.0);
        let p = f.propose(1.3000000000000003, f64::INFINITY);
        assert_eq!(p.end, 1.0 + 4.0 * 0.1);
        // Never rejected, whatever the error.
        assert_eq!(f.judge(&p, Some(1e3), true), Verdict::Accept { forced: false, jump: false });
        let mut c = Controller::new(StepMode::Prescribed { steps: vec![0.1, 0.3, 0.2], jumps: vec![] }, &alg(), 0.0);
        let mut t = 0.0;
        let mut steps = Vec::new();
        for _ in 0..4 {
            let p = c.propose(t, 0.6);
            steps.push((p.h, p.lands));
            assert_eq!(c.judge(&p, Some(50.0), true), Verdict::Accept { forced: false, jump: false });
            t = p.end;
        }
        // After the list, the last one again; 0.1 + 0.3 + 0.2 lands on the forced
        // point 0.6 (within rounding) without being shortened.
        assert_eq!(steps, vec![(0.1, false), (0.3, false), (0.2, true), (0.2, false)]);
    }

    #[test]
    fn the_bisections_of_a_jump_count_against_max_rejections() {
        // A jump just after t = 0 located to jump_resolution 1e-12 from a 1 s step
        // takes 1 PI rejection (to 0.2 s) and log2(0.2 / 1e-12) = 38 bisections:
        // more than max_rejections = 30, which bounds them (the run fails naming
        // time, step and connection) instead of bisecting on.
        let mut ec = control(true);
        ec.on_jump = OnJump::Restart;
        ec.jump_resolution = 1e-12;
        let mut a = alg();
        a.step = 1.0;
        a.min_step = 1e-15;
        let mut c = Controller::new(StepMode::Controlled(ec), &a, 0.0);
        let mut verdicts = Vec::new();
        for _ in 0..100 {
            let p = c.propose(0.0, f64::INFINITY);
            let v = c.judge(&p, Some(100.0), true);
            verdicts.push(v);
            if !matches!(v, Verdict::Retry { .. }) {
                break;
            }
        }
        assert_eq!(verdicts.len(), 31, "{verdicts:?}");
        assert_eq!(verdicts[30], Verdict::GiveUp(GiveUp::TooManyRejections(31)));
    }

    /// An adversary for the controller: the error of an attempt `(t, end]` of length `h`.
    #[derive(Clone, Copy, Debug)]
    enum Adversary {
        /// A staircase with tread `tread` whose edges lie at `phase + n tread`:
        /// 100 when the step holds an edge, else 0 (the held output a zero slope
        /// predicts exactly), like the Reference VanDerPol's fixed internal steps.
        Staircase { tread: f64, phase: f64 },
        /// Always above the tolerance by this factor, whatever the step.
        Flat(f64),
        /// Rises as the step falls (`0.1 / h`).
        Inverse,
        /// Log-uniform between 1e-3 and 1e4, from a seed (xorshift).
        Random(u64),
    }

    fn error(a: &mut Adversary, t: f64, end: f64) -> f64 {
        match a {
            Adversary::Staircase { tread, phase } => {
                let n = ((t - *phase) / *tread).floor() + 1.0;
                if *phase + n * *tread <= end {
                    100.0
                } else {
                    0.0
                }
            }
            Adversary::Flat(e) => *e,
            Adversary::Inverse => 0.1 / (end - t),
            Adversary::Random(x) => {
                *x ^= *x << 13;
                *x ^= *x >> 7;
                *x ^= *x << 17;
                10f64.powf(-3.0 + 7.0 * (*x >> 11) as f64 / (1u64 << 53) as f64)
            }
        }
    }

    #[test]
    fn no_error_sequence_makes_the_controller_loop() {
        // What must hold for any errors (the issue: the Reference VanDerPol, a
        // staircase of 0.01 s treads whose edges a step reaches 1e-5 s early,
        // with output points every 0.01 s, looped at t = 6.78899 s: the bisection's
        // retry of 0.001 s was stretched onto the output point 0.00101 s away,
        // the step just rejected, forever, and bisections were not counted):
        // (1) a retry is strictly shorter than the attempt it replaces, (2) at most
        // max_rejections consecutive rejections, then an accept or a give-up,
        // (3) an accepted step moves time forward.
        let max_rejections = 30;
        let mut cases = 0;
        for on_jump in [OnJump::Restart, OnJump::MinStep] {
            for accept in [true, false] {
                for interval in [None, Some(0.01), Some(0.0101), Some(0.1)] {
                    let mut adversaries = vec![
                        Adversary::Staircase { tread: 0.01, phase: -1e-5 },
                        Adversary::Flat(1.0001),
                        Adversary::Flat(1e6),
                        Adversary::Inverse,
                    ];
                    for k in 0..16u64 {
                        adversaries.push(Adversary::Staircase { tread: 0.01, phase: -1e-5 * (k as f64 * 37.0) });
                        adversaries.push(Adversary::Random(0x9E37_79B9_7F4A_7C15 ^ (k * 0x1234_5678 + 1)));
                    }
                    for mut a in adversaries {
                        let mut ec = control(accept);
                        ec.on_jump = on_jump;
                        ec.max_rejections = max_rejections;
                        ec.jump_resolution = 1e-3;
                        let mut c = Controller::new(StepMode::Controlled(ec), &alg(), 0.0);
                        let (mut t, mut k_out, mut run, mut last) = (0.0, 1u64, 0u32, f64::INFINITY);
                        let mut attempts = 0u64;
                        while t < 0.2 {
                            let forced = interval.map_or(0.2, |iv| (k_out as f64 * iv).min(0.2));
                            let p = c.propose(t, forced);
                            assert!(p.end > t && p.h > 0.0, "{a:?}: no progress from t = {t}: {p:?}");
                            assert!(p.h < last, "{a:?}, interval {interval:?}: retry {} not shorter than the rejected {last} at t = {t}", p.h);
                            attempts += 1;
                            let e = error(&mut a, t, p.end);
                            match c.judge(&p, Some(e), true) {
                                Verdict::Accept { .. } => {
                                    t = p.end;
                                    if interval.is_some_and(|iv| t >= k_out as f64 * iv * (1.0 - 1e-12)) {
                                        k_out += 1;
                                    }
                                    (run, last) = (0, f64::INFINITY);
                                }
                                Verdict::Retry { next } => {
                                    run += 1;
                                    assert!(run <= max_rejections, "{a:?}, interval {interval:?}: {run} consecutive rejections at t = {t} (retry {next})");
                                    last = p.h;
                                }
                                Verdict::GiveUp(_) => break,
                            }
                            assert!(attempts < 1_000_000, "{a:?}: {attempts} attempts, still at t = {t}");
                        }
                        cases += 1;
                    }
                }
            }
        }
        assert_eq!(cases, 2 * 2 * 4 * 36);
    }

    /// Linear extrapolation (`k = 2`, first step 0.01 s) with `step_law = "integral"`.
    fn integral() -> Controller {
        let ec = ErrorControl { step_law: StepLaw::Integral, ..control(true) };
        Controller::new(StepMode::Controlled(ec), &alg(), 0.0)
    }

    #[test]
    fn the_integral_law_grows_by_the_error_alone() {
        // k = 2: h_new = h * 0.9 * err^(-1/2), the previous error left out.
        // err 0.25: 0.01 * 0.9 * 2 = 0.018; then err 0.5: 0.018 * 0.9 * 2^0.5
        // (the PI law would give 0.018 * 0.9 * 0.5^(-0.35) * 0.25^(0.2)).
        let mut c = integral();
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(0.25), true), Verdict::Accept { forced: false, jump: false });
        assert!(close(c.step(), 0.018), "{}", c.step());
        let p = c.propose(p.end, f64::INFINITY);
        c.judge(&p, Some(0.5), true);
        let h2 = 0.018 * 0.9 * 2f64.sqrt();
        assert!(close(c.step(), h2), "{} vs {h2}", c.step());
        // The same clamp (0.9 * 1e4 -> max_growth 2), the same rejection law
        // (err 4: 0.9 * 4^(-1/2) = 0.45) and no growth on the step after a rejection.
        let mut c = integral();
        let p = c.propose(0.0, f64::INFINITY);
        c.judge(&p, Some(1e-8), true);
        assert_eq!(c.step(), 0.02);
        let p = c.propose(0.02, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(4.0), true), Verdict::Retry { next: 0.45 * 0.02 });
        let p = c.propose(0.02, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(1e-8), true), Verdict::Accept { forced: false, jump: false });
        assert_eq!(c.step(), 0.45 * 0.02);
    }

    /// Steps away from a steep feature at t = 0 (a friction reversal) whose error
    /// is `C (h / d)^3`, `d` the distance of the step's start from the feature
    /// (quadratic extrapolation, k = 3): the accepted steps from `d = 1e-7 s`, `h
    /// = 1e-9 s`, with rejected steps retried as the controller says.
    fn steps_away_from_a_feature(law: StepLaw, c3: f64, n: usize) -> Vec<(f64, f64)> {
        let a = AlgorithmConfig { extrapolation: 2, step: 1e-9, min_step: 1e-12, max_step: 1e6, ..AlgorithmConfig::default() };
        let ec = ErrorControl { step_law: law, ..control(true) };
        let mut c = Controller::new(StepMode::Controlled(ec), &a, 1e-7);
        let (mut t, mut accepted) = (1e-7, Vec::new());
        while accepted.len() < n {
            let p = c.propose(t, f64::INFINITY);
            let e = c3 * (p.h / t).powi(3);
            if let Verdict::Accept { .. } = c.judge(&p, Some(e), true) {
                accepted.push((p.h, e));
                t = p.end;
            }
        }
        accepted
    }

    #[test]
    fn away_from_a_steep_feature_the_integral_law_grows_faster_at_the_same_error_test() {
        // C = 5.4 is the inline-4's ring friction after a dead centre (the trace of
        // scenarios/i4_1800rpm.toml: err 0.05 at h = 0.21 d). With h = c d the error
        // C c^3 stays the same from step to step while d grows by 1 + c, so each law
        // settles where its growth factor at that error is 1 + c (by hand):
        // integral: 1 + c = 0.9 / (C^(1/3) c), i.e. c (1 + c) = 0.9 C^(-1/3), the root
        //   c = (sqrt(1 + 4 * 0.9 C^(-1/3)) - 1) / 2 = 0.3735 (err 0.281);
        // PI: 1 + c = 0.9 (C c^3)^(-0.7/3 + 0.4/3) = 0.9 C^(-0.1) c^(-0.3),
        //   solved here by bisection: c = 0.2116 (err 0.0512).
        // The trace shows the PI's: steps growing 1.21x a step at err 0.05.
        let c3: f64 = 5.4;
        let a = 0.9 * c3.powf(-1.0 / 3.0);
        let c_integral = ((1.0 + 4.0 * a).sqrt() - 1.0) / 2.0;
        let (mut lo, mut hi) = (1e-3, 1.0);
        for _ in 0..100 {
            let mid: f64 = 0.5 * (lo + hi);
            if 1.0 + mid > 0.9 * c3.powf(-0.1) * mid.powf(-0.3) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let c_pi = 0.5 * (lo + hi);
        assert!((c_integral - 0.3735).abs() < 1e-4 && (c_pi - 0.2116).abs() < 1e-4, "{c_integral} {c_pi}");
        // The integral law's map contracts by c / (1 + c) a step; the PI law's, with
        // its memory of the previous error, more slowly. Measured after 60 steps:
        // integral growth exactly 1 + c, error 2.2e-16 off C c^3 (bounds 1e-14, 1e-15);
        // PI 6.5e-10 and 8.8e-9 off (bounds 2e-9, 2.7e-8).
        for (law, c, growth_bound, error_bound) in [(StepLaw::Integral, c_integral, 1e-14, 1e-15), (StepLaw::Pi, c_pi, 2e-9, 2.7e-8)] {
            let steps = steps_away_from_a_feature(law, c3, 60);
            let (h1, _) = steps[58];
            let (h2, e2) = steps[59];
            assert!((h2 / h1 - (1.0 + c)).abs() < growth_bound, "{law:?}: growth {} against 1 + c = {}", h2 / h1, 1.0 + c);
            assert!((e2 / (c3 * c.powi(3)) - 1.0).abs() < error_bound, "{law:?}: error {e2} against {}", c3 * c.powi(3));
            assert!(steps.iter().all(|&(_, e)| e <= 1.0));
        }
        // So the step grows 1000x, from 1e-7 s to 1e-4 s, in about ln(1000) / ln(1 + c)
        // steps: 21.7 against 36.0 (counted: 22 against 35).
        let to_1000x = |law| {
            let steps = steps_away_from_a_feature(law, c3, 60);
            let at = |h0: f64| steps.iter().position(|&(h, _)| h >= h0).unwrap();
            at(1e-4) - at(1e-7)
        };
        assert_eq!((to_1000x(StepLaw::Integral), to_1000x(StepLaw::Pi)), (22, 35));
    }
}

/// Cases the first tests left open (found by mutation testing,
/// `scripts/mutants controller`): the order of the start steps, the step of
/// a fixed grid that does not start at zero, the landing of a retry.
/// Expected values are the module's laws worked by hand.
#[cfg(test)]
mod law_tests {
    use super::*;

    /// The scenario defaults (as in the tests above) with this `on_jump`.
    fn control(on_jump: OnJump) -> ErrorControl {
        ErrorControl { on_jump, ..super::tests::control(true) }
    }

    /// Quadratic extrapolation (`k_full = 3`), first step 0.01 s.
    fn quadratic(on_jump: OnJump) -> Controller {
        let a = AlgorithmConfig { extrapolation: 2, step: 0.01, min_step: 1e-6, ..AlgorithmConfig::default() };
        Controller::new(StepMode::Controlled(control(on_jump)), &a, 0.0)
    }

    /// Linear extrapolation (`k = 2`), first step 0.01 s, min_step 1e-6 s.
    fn linear(ec: ErrorControl) -> Controller {
        let a = AlgorithmConfig { extrapolation: 1, step: 0.01, min_step: 1e-6, ..AlgorithmConfig::default() };
        Controller::new(StepMode::Controlled(ec), &a, 0.0)
    }

    #[test]
    fn a_start_step_is_judged_at_the_order_its_history_gives() {
        // Rejection law h_new = h max(max_shrink, safety err^(-1/k)) with err = 4:
        // order 0 (k = 1): 0.9 / 4 = 0.225; order 1 (k = 2): 0.9 / 2 = 0.45;
        // order 2 and above (k = 3, the configured order caps it): 0.9 * 4^(-1/3).
        for (q, fac) in [(0, 0.225), (1, 0.45), (2, 0.9 * 4f64.powf(-1.0 / 3.0)), (5, 0.9 * 4f64.powf(-1.0 / 3.0))] {
            let mut c = quadratic(OnJump::MinStep);
            c.use_order(q);
            let p = c.propose(0.0, f64::INFINITY);
            match c.judge(&p, Some(4.0), true) {
                Verdict::Retry { next } => assert!((next - 0.01 * fac).abs() < 1e-15, "order {q}: retry {next}, expected {}", 0.01 * fac),
                v => panic!("order {q}: {v:?}"),
            }
        }
        // Acceptance law at order 0 (k = 1), err_prev = 1: 0.9 * 0.25^(-0.7) = 0.9 * 4^0.7
        // (2.39), clamped to max_growth 2.
        let mut c = quadratic(OnJump::MinStep);
        c.use_order(0);
        let p = c.propose(0.0, f64::INFINITY);
        c.judge(&p, Some(0.25), true);
        assert_eq!(c.step(), 0.02);
        // ... and at order 2 (k = 3): 0.9 * 4^(0.7/3) = 1.248, inside the clamp.
        let mut c = quadratic(OnJump::MinStep);
        c.use_order(2);
        let p = c.propose(0.0, f64::INFINITY);
        c.judge(&p, Some(0.25), true);
        let h = 0.01 * 0.9 * 4f64.powf(0.7 / 3.0);
        assert!((c.step() - h).abs() < 1e-15, "{} vs {h}", c.step());
    }

    #[test]
    fn a_flat_error_at_the_start_is_no_jump() {
        // With on_jump = "restart", a defect that does not fall when the step is
        // at least halved is a jump, except below the configured order (a signal
        // starting at zero has the relative error 1 / rtol at order 0, flat in the
        // step): there it is shrunk by the PI law, 0.9 * 80^(-1) = 0.01125 -> 0.2.
        for (q, jump) in [(0, false), (2, true)] {
            let mut c = quadratic(OnJump::Restart);
            c.use_order(q);
            let p = c.propose(0.0, f64::INFINITY);
            assert_eq!(c.judge(&p, Some(100.0), true), Verdict::Retry { next: 0.2 * 0.01 });
            let p = c.propose(0.0, f64::INFINITY);
            // Same error at 0.002 <= 0.01 / 2: at full order a jump, bisected to 0.001.
            let next = if jump { 0.001 } else { 0.2 * 0.002 };
            assert_eq!(c.judge(&p, Some(80.0), true), Verdict::Retry { next }, "order {q}");
        }
    }

    #[test]
    fn a_fixed_step_off_a_zero_start_is_the_distance_to_the_next_grid_point() {
        // Grid 2 + n 0.25 (exact binary fractions): from t = 2 the step is 0.25
        // to 2.25, from 2.5 0.25 to 2.75; `h` is what the unit is asked to step,
        // so it must be `end - t`, not only `end` on the grid.
        let mut f = Controller::new(StepMode::Fixed(0.25), &AlgorithmConfig::default(), 2.0);
        for (t, h, end) in [(2.0, 0.25, 2.25), (2.5, 0.25, 2.75)] {
            let p = f.propose(t, f64::INFINITY);
            assert_eq!((p.h, p.end), (h, end), "from t = {t}");
        }
    }

    #[test]
    fn a_retry_that_reaches_a_forced_point_within_rounding_lands_on_it() {
        // A rejection of 0.01 with err 4 asks for 0.45 * 0.01 = 0.0045000000000000005
        // (or within an ulp of it); an output point at 0.0045 lies within 1e-12 of
        // that retry, so it lands there (no sliver of an ulp, no split into two
        // 0.00225 steps)...
        let mut c = linear(control(OnJump::MinStep));
        let p = c.propose(0.0, f64::INFINITY);
        let Verdict::Retry { next } = c.judge(&p, Some(4.0), true) else { panic!() };
        assert!((next - 0.0045).abs() < 1e-15, "{next}");
        let p = c.propose(0.0, 0.0045);
        assert_eq!((p.h, p.end, p.lands), (0.0045, 0.0045, true));
        // ... but is never stretched onto one 0.5 % beyond it (a fresh step would be):
        // the two equal steps to 0.004522 instead.
        let mut c = linear(control(OnJump::MinStep));
        let p = c.propose(0.0, f64::INFINITY);
        c.judge(&p, Some(4.0), true);
        let p = c.propose(0.0, 0.004522);
        assert_eq!((p.h, p.lands, p.shortened), (0.5 * 0.004522, false, true));
    }

    #[test]
    fn an_error_of_exactly_one_passes() {
        // The error test is err <= 1 (Hairer, Norsett, Wanner I, sec. II.4): err = 1
        // is accepted, neither rejected nor, at min_step, counted as forced.
        for step in [0.01, 1e-6] {
            let a = AlgorithmConfig { extrapolation: 1, step, min_step: 1e-6, ..AlgorithmConfig::default() };
            let mut c = Controller::new(StepMode::Controlled(control(OnJump::MinStep)), &a, 0.0);
            let p = c.propose(0.0, f64::INFINITY);
            assert_eq!(c.judge(&p, Some(1.0), true), Verdict::Accept { forced: false, jump: false }, "step {step}");
        }
    }

    #[test]
    fn a_located_jump_resumes_from_the_step_before_its_rejections() {
        // An accepted step with err 0.25 grows the step to h1 = 0.01 * 0.9 * 2^0.7;
        // a jump then located by bisection (as in the jump test above) is accepted
        // and the controller goes on with h1, its step before the rejections.
        let mut c = restart_controller();
        let p = c.propose(0.0, f64::INFINITY);
        c.judge(&p, Some(0.25), true);
        let h1 = c.step();
        assert!((h1 - 0.01 * 0.9 * 2f64.powf(0.7)).abs() < 1e-15);
        let t = p.end;
        // err 100: PI shrink to 0.2 h1; err 80 there: a jump, bisected until the
        // failing step is at most 1e-3 long, then accepted.
        let mut verdicts = Vec::new();
        let mut at = t;
        for _ in 0..10 {
            let p = c.propose(at, f64::INFINITY);
            let e = if verdicts.is_empty() { 100.0 } else { 80.0 };
            let v = c.judge(&p, Some(e), true);
            verdicts.push(v);
            if let Verdict::Accept { jump, .. } = v {
                assert!(jump, "{verdicts:?}");
                at = p.end;
                break;
            }
        }
        assert!(at > t, "{verdicts:?}");
        assert_eq!(c.step(), h1, "{verdicts:?}");
    }

    #[test]
    fn prescribed_steps_replay_their_jumps_and_land_only_within_rounding() {
        // The replay of a run whose second accepted step carried a jump marks that
        // step, and only it, as a jump (its extrapolation restart is replayed).
        let mut c = Controller::new(StepMode::Prescribed { steps: vec![0.001; 3], jumps: vec![1] }, &AlgorithmConfig::default(), 0.0);
        let mut t = 0.0;
        let mut jumps = Vec::new();
        for _ in 0..3 {
            let p = c.propose(t, f64::INFINITY);
            let Verdict::Accept { jump, .. } = c.judge(&p, None, true) else { panic!() };
            jumps.push(jump);
            t = p.end;
        }
        assert_eq!(jumps, [false, true, false]);
        // A prescribed step lands on a forced point within 1e-9 of its length
        // (rounding of the sums it came from), not 1e-8 s away from it.
        let mut c = Controller::new(StepMode::Prescribed { steps: vec![0.001], jumps: vec![] }, &AlgorithmConfig::default(), 0.0);
        assert!(c.propose(0.0, 0.001 * (1.0 + 1e-10)).lands);
        assert!(!c.propose(0.0, 0.001 + 1e-8).lands);
    }

    #[test]
    fn an_error_that_halves_with_the_step_is_no_jump_for_on_jump_min_step() {
        // err 100 at 0.01, then 40 at 0.002 (<= half the step): the error more than
        // halved, so it is no jump (the rule: a retry with at most half the step that
        // does not halve the error); PI shrink max(0.2, 0.9 * 40^(-1/2) = 0.142) = 0.2.
        // (err 80 there is a jump: straight to min_step, the test further up.)
        let mut c = linear(control(OnJump::MinStep));
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(100.0), true), Verdict::Retry { next: 0.2 * 0.01 });
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(40.0), true), Verdict::Retry { next: 0.2 * (0.2 * 0.01) });
    }

    #[test]
    fn a_passing_step_while_a_jump_is_located_bisects_what_is_left() {
        // on_jump = "restart", resolution 2.5e-4: err 100 at 0.01 -> 0.002; err 80
        // there: a jump in (0, 0.002], bisected to 0.001. [0, 0.001] passes, so the
        // jump lies in (0.001, 0.002]: the next step is half of that rest, 0.0005
        // (not the PI law's step, which after a rejection stays at 0.001).
        let mut ec = control(OnJump::Restart);
        ec.jump_resolution = 2.5e-4;
        let mut c = linear(ec);
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(100.0), true), Verdict::Retry { next: 0.002 });
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(80.0), true), Verdict::Retry { next: 0.001 });
        let p = c.propose(0.0, f64::INFINITY);
        assert_eq!(c.judge(&p, Some(0.1), true), Verdict::Accept { forced: false, jump: false });
        let p = c.propose(0.001, f64::INFINITY);
        assert!((p.h - 0.0005).abs() < 1e-15, "{}", p.h);
    }

    /// on_jump = "restart" (resolution 1e-3) from t = 0 with step 0.01: the
    /// verdicts on a sequence of rejected attempts at `t`, each with its error.
    fn restart_verdicts(c: &mut Controller, t: f64, errors: &[f64]) -> Vec<(f64, Verdict)> {
        errors
            .iter()
            .map(|&e| {
                let p = c.propose(t, f64::INFINITY);
                (p.h, c.judge(&p, Some(e), true))
            })
            .collect()
    }

    fn restart_controller() -> Controller {
        linear(control(OnJump::Restart))
    }

    /// The retry is a bisection (half the attempt): the defect was taken for a jump.
    fn bisected(h: f64, v: Verdict) -> bool {
        matches!(v, Verdict::Retry { next } if (next - 0.5 * h).abs() < 1e-15)
    }

    #[test]
    fn the_jump_reference_is_renewed_when_the_error_falls_as_h_to_the_k() {
        // err 100 at 0.01 (reference), 4 at 0.002: the error fell 25x for a 5x
        // shorter step, as an error of order h^2 does: no jump, and the reference
        // becomes this rejection. Then 3 at 0.0009 (0.45 of 0.002): at most half
        // the step, error not halved against 4: a jump, and 0.0009 <= 1e-3 is
        // the resolution: accepted as the step carrying it. (Against the first
        // reference, 100, the error 3 did halve: no jump.)
        let mut c = restart_controller();
        let v = restart_verdicts(&mut c, 0.0, &[100.0, 4.0, 3.0]);
        assert_eq!(v[1].1, Verdict::Retry { next: 0.45 * 0.002 }, "{v:?}");
        assert_eq!(v[2].1, Verdict::Accept { forced: false, jump: true }, "{v:?}");
    }

    #[test]
    fn the_jump_reference_is_kept_while_the_step_shrinks_less_than_half() {
        // err 1.5 at 0.01, then steps of 0.735, 0.76, 0.82 of the one before
        // (PI law) with errors 1.4, 1.2, 1.1: no retry is half of 0.01 until
        // 0.0046, where 1.1 >= 1.5 / 2: a jump against the first rejection, and
        // 0.0046 > 1e-3: bisected. Before that, ordinary PI shrinks.
        let mut c = restart_controller();
        let v = restart_verdicts(&mut c, 0.0, &[1.5, 1.4, 1.2, 1.1]);
        for (h, verdict) in &v[..3] {
            assert!(*h > 0.005 && !bisected(*h, *verdict), "{v:?}");
        }
        assert!(v[3].0 <= 0.005 && bisected(v[3].0, v[3].1), "{v:?}");
        // err 3 at 0.01, then 1.4 at 0.0052 (the step shrank less than half, the
        // error more than half): the reference stays 3; then 1.5 at 0.0040 (<= half
        // of 0.01, 1.5 >= 3 / 2): a jump, bisected.
        let mut c = restart_controller();
        let v = restart_verdicts(&mut c, 0.0, &[3.0, 1.4, 1.5]);
        assert!(v[1].0 > 0.005 && !bisected(v[1].0, v[1].1), "{v:?}");
        assert!(v[2].0 <= 0.005 && bisected(v[2].0, v[2].1), "{v:?}");
    }

    #[test]
    fn a_rejection_beyond_the_suspected_interval_starts_a_new_reference() {
        // err 100 on (0, 0.01] makes it the suspect; then (0, 0.002], (0.002, 0.004],
        // (0.004, 0.008] pass (errors 1e-8, the step doubling after the first).
        // The next attempt (0.008, 0.016] reaches beyond 0.01: it is its own
        // reference (err 10), not judged against (0, 0.01]; its retry of 0.0023
        // with err 6 (>= 10 / 2, at most half of 0.008) is a jump: bisected.
        let mut c = restart_controller();
        let mut t = 0.0;
        let p = c.propose(t, f64::INFINITY);
        c.judge(&p, Some(100.0), true);
        for _ in 0..3 {
            let p = c.propose(t, f64::INFINITY);
            assert_eq!(c.judge(&p, Some(1e-8), true), Verdict::Accept { forced: false, jump: false });
            t = p.end;
        }
        assert!((t - 0.008).abs() < 1e-15, "{t}");
        let v = restart_verdicts(&mut c, t, &[10.0, 6.0]);
        assert!(t + v[0].0 > 0.01 && !bisected(v[0].0, v[0].1), "{v:?}");
        assert!(bisected(v[1].0, v[1].1), "{v:?}");
    }

    #[test]
    fn a_suspected_jump_outlives_passing_steps_inside_its_interval() {
        // err 100 on (0, 0.01] makes it the suspect; (0, 0.002] passes, and
        // (0.002, 0.004], still inside it, fails with 80 (at most half of 0.01, not
        // half of 100): the jump, bisected, although a step passed in between.
        let mut c = restart_controller();
        let v = restart_verdicts(&mut c, 0.0, &[100.0, 1e-8]);
        assert_eq!(v[1], (0.002, Verdict::Accept { forced: false, jump: false }));
        let v = restart_verdicts(&mut c, 0.002, &[80.0]);
        assert!(bisected(v[0].0, v[0].1), "{v:?}");
    }

    #[test]
    fn after_a_discard_and_a_jump_the_step_before_both_is_resumed() {
        // Grown to h1 = 0.01 * 0.9 * 2^0.7; a unit discards h1 (retry h1 / 2);
        // then err 100 and 80: a jump, located and accepted. The run of
        // rejections began with the discard: the controller resumes with h1.
        let mut c = restart_controller();
        let v = restart_verdicts(&mut c, 0.0, &[0.25]);
        let h1 = c.step();
        assert_eq!(c.discarded(h1), Ok(0.5 * h1));
        let v = restart_verdicts(&mut c, v[0].0, &[100.0, 80.0, 80.0]);
        assert_eq!(v[2].1, Verdict::Accept { forced: false, jump: true }, "{v:?}");
        assert_eq!(c.step(), h1);
    }
}
