//! Integrating a model-exchange unit between two communication points: the
//! solvers (`rk45`: Dormand-Prince 5(4), [`dopri`]; `bdf`: variable-order,
//! variable-step BDF 1..5, [`bdf`]), the weighted error norm they share, and
//! state-event location on the solver's dense output ([`integrate`]).
//!
//! The model is seen only through [`Ode`], so this module is tested against
//! closed forms on plain Rust right-hand sides; `crate::fmi::me` implements
//! [`Ode`] over an FMU's `fmi2GetDerivatives`, `fmi2GetEventIndicators`,
//! `fmi2GetDirectionalDerivative` and `fmi2CompletedIntegratorStep`, and does
//! the FMI event handling (event mode, event iteration, time events) around
//! the calls of [`integrate`].
//!
//! Why hand-written and not diffsol or SUNDIALS' CVODE (through FFI): the
//! `bdf` solver's whole state is kept across communication points and saved
//! with the FMU state for an exact rollback ([`History`], a `Clone` value),
//! which neither lets a caller copy and restore; event indicators are evaluated
//! on the solver's dense output between steps, `fmi2CompletedIntegratorStep` is
//! called after every accepted step and must be able to stop there, and every
//! right-hand side is a `&mut` FMU call that may fail with an FMI status. The
//! two methods are short (a Dormand-Prince step with its dense output; CVODE's
//! BDF in backward-difference form with a dense Newton solve by nalgebra's LU),
//! and measured beside fmpy's CVODE on the same FMUs they meet its accuracy at
//! its cost (`book/src/explanation/model-exchange-solver.md`, `cargo bench -p e2e-tests --bench
//! me_vs_fmpy`). A choice to revisit if a unit needs sparse Jacobians or very
//! many states.
//!
//! Architecture invariant: pure; no FMU call, no I/O; every failure is a
//! [`SolveError`] naming the time (never a panic on what the model returns).

pub mod bdf;
pub mod dopri;

/// A system `dx/dt = f(t, x)` with event indicators `z(t, x)`.
pub trait Ode {
    /// What a model call can fail with.
    type Error;
    /// `dx = f(t, x)`.
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error>;
    /// `df/dx` at `(t, x)`, column-major into `jac` (`n * n`); `Ok(false)` when
    /// the model has no Jacobian (the default: the solver then uses finite differences).
    fn jacobian(&mut self, _t: f64, _x: &[f64], _jac: &mut [f64]) -> Result<bool, Self::Error> {
        Ok(false)
    }
    /// The event indicators `z(t, x)` (`z` may be empty; the default has none).
    fn indicators(&mut self, _t: f64, _x: &[f64], _z: &mut [f64]) -> Result<(), Self::Error> {
        Ok(())
    }
    /// Called after every accepted step with its end point; `Ok(true)` asks for
    /// an event there (a step event, FMI 2.0 `enterEventMode`; the default never does).
    fn completed_step(&mut self, _t: f64, _x: &[f64]) -> Result<bool, Self::Error> {
        Ok(false)
    }
}

/// The solver of a model-exchange unit (`[[unit]] solver`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Method {
    /// `"bdf"`: variable-order (1..5), variable-step backward differentiation
    /// formulas with a Newton solve; for stiff models.
    Bdf,
    /// `"rk45"`: Dormand-Prince 5(4) with local extrapolation and its 4th-order
    /// dense output; for non-stiff models.
    Rk45,
}

impl Method {
    /// Every method, in the order the docs list them.
    pub const ALL: [Method; 2] = [Method::Bdf, Method::Rk45];

    /// The scenario spelling (also how an isolated unit's host is told).
    pub fn name(self) -> &'static str {
        match self {
            Method::Bdf => "bdf",
            Method::Rk45 => "rk45",
        }
    }

    /// The method of a scenario spelling ([`Method::name`]), none for another word.
    pub fn parse(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// The default absolute tolerance of a model-exchange unit over its relative
/// one (`atol = 1e-3 rtol`, times each state's nominal): the solvers' error
/// weights are CVODE's, `1 / (rtol |x_i| + atol nominal_i)`, and with fmpy's
/// choice `atol = rtol` a state far below its nominal (VanDerPol's x1 on the slow
/// branch, about 1e-3 at mu = 1000, nominal 1) is held only to `rtol / |x1|` =
/// 1e3 rtol of itself; its error is integrated into x0's phase and shows
/// where the slow branch ends: 67 rtol of x0's scale at rtol 1e-6 (CVode 166).
/// At `1e-3 rtol` (the master's own default for coupling variables) the
/// bound is relative down to a thousandth of the nominal: 8.3 rtol with 1.63 times
/// CVode's right-hand sides (1,166 and 714); on the lag and Dahlquist within 2.1
/// rtol at 0.92-1.83 times CVode's, on grids of 1 ms to 10 s (measured on the
/// FMUs, `book/src/explanation/model-exchange-solver.md`). Tighter buys little
/// there: pure relative control (`1e-6 rtol`) gives VanDerPol 5.7 rtol with
/// 1,385 right-hand sides (plain Rust right-hand side, analytic Jacobian).
pub const ATOL_PER_RTOL: f64 = 1e-3;

/// Tolerances of the local error: component `i` is weighted by
/// `1 / (atol * nominal_i + rtol * |x_i|)`.
#[derive(Clone, Debug)]
pub struct Tolerances {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance, times each state's nominal value.
    pub atol: f64,
    /// The states' nominal values (`fmi2GetNominalsOfContinuousStates`; 1 when unknown).
    pub nominals: Vec<f64>,
}

impl Tolerances {
    /// The error weights at `x` (and `y`, the larger magnitude of the two).
    pub fn weights(&self, x: &[f64], y: &[f64], w: &mut [f64]) {
        for i in 0..w.len() {
            let nom = self.nominals.get(i).copied().unwrap_or(1.0).abs().max(1e-300);
            w[i] = 1.0 / (self.atol * nom + self.rtol * x[i].abs().max(y[i].abs()));
        }
    }
}

/// The weighted root-mean-square norm of `e` (the solvers' error norm).
pub fn wrms(e: &[f64], w: &[f64]) -> f64 {
    if e.is_empty() {
        return 0.0;
    }
    (e.iter().zip(w).map(|(a, b)| (a * b) * (a * b)).sum::<f64>() / e.len() as f64).sqrt()
}

/// Why an integration failed.
#[derive(Debug)]
pub enum SolveError<E> {
    /// The model call failed.
    Model(E),
    /// The model returned a non-finite derivative (state index), or the solution became non-finite.
    NonFinite {
        /// Time, s.
        t: f64,
        /// Index of the state.
        state: usize,
    },
    /// The step size fell below the time resolution without meeting the tolerance.
    StepTooSmall {
        /// Time, s.
        t: f64,
        /// The step, s.
        h: f64,
    },
}

impl<E> From<E> for SolveError<E> {
    fn from(e: E) -> Self {
        SolveError::Model(e)
    }
}

/// Counters of one unit's integration, for the summary and the benchmark.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (error test or Newton failure).
    pub rejected: u64,
    /// Right-hand-side evaluations (including those of finite-difference Jacobians).
    pub rhs: u64,
    /// Jacobian evaluations (model or finite differences).
    pub jacobians: u64,
    /// Located state events.
    pub state_events: u64,
}

/// Where [`integrate`] stopped (the state there is in `x`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// At the end of the span.
    Reached,
    /// Event indicator `indicator` changed sign: `t` is the first time found
    /// after the crossing, within the location tolerance of it.
    StateEvent {
        /// Time, s.
        t: f64,
        /// Index of the (first) indicator that changed sign.
        indicator: usize,
    },
    /// `completed_step` asked for an event at `t`.
    StepEvent {
        /// Time, s.
        t: f64,
    },
}

/// One solver's state: step and dense output.
pub(crate) trait Stepper {
    /// Try a step from the current point, not past `stop` when given; `Ok(true)`
    /// accepted (the current point moved to its end), `Ok(false)` rejected (a
    /// smaller step is set).
    fn step<O: Ode>(&mut self, ode: &mut O, stop: Option<f64>, stats: &mut Stats) -> Result<bool, SolveError<O::Error>>;
    /// Current point.
    fn t(&self) -> f64;
    /// Start of the last accepted step (the current point before it).
    fn t_old(&self) -> f64;
    /// Current state.
    fn x(&self) -> &[f64];
    /// The dense output of the last accepted step at `t` (between its ends).
    fn dense(&self, t: f64, out: &mut [f64]);
    /// The next step size the solver will try.
    fn h(&self) -> f64;
}

/// The `bdf` solver kept from one span to the next (its history, order, step,
/// Jacobian and LU), or none (the next span restarts it at order 1). Part of a
/// model-exchange unit's saved state.
#[derive(Clone, Debug, Default)]
pub struct History {
    bdf: Option<bdf::Bdf>,
    /// The right-hand side at a point where the solver was forgotten after a jump
    /// (time, state, `f`): the restart there begins with it instead of evaluating it again.
    start_rhs: Option<(f64, Vec<f64>, Vec<f64>)>,
}

impl History {
    /// Forget the solver: the next span restarts (after an event, or when the states changed).
    pub fn clear(&mut self) {
        self.bdf = None;
        self.start_rhs = None;
    }

    /// The kept solver's order (none after a restart).
    pub fn order(&self) -> Option<usize> {
        self.bdf.as_ref().map(|b| b.order())
    }

    /// Go on across a jump of the right-hand side at `t` (the model's inputs were
    /// set to new values there, and `ode` sees the new ones), or forget the solver.
    /// The kept solver goes on when the jump moves its next step by no more than
    /// the step's local-error tolerance, `||h (f(t, x) - p'(t))||_wrms <= 1`
    /// ([`JUMP_KEPT`]; `p` the kept interpolation polynomial, whose slope at `t`
    /// is the right-hand side before the jump, `h` the next step, the error
    /// weights at `x`): the next step's corrector absorbs a change of that size
    /// and its error test sees it, so the history (order, step, Jacobian) holds;
    /// a larger jump restarts at order 1 as at an event, from the right-hand side
    /// evaluated here. Costs one right-hand side when the solver goes on, none
    /// when it restarts; `x` must be the solver's state at `t` (the end of its
    /// last step).
    pub fn keep_across_jump<O: Ode>(&mut self, ode: &mut O, t: f64, x: &[f64], tol: &Tolerances, stats: &mut Stats) -> Result<(), SolveError<O::Error>> {
        let Some(b) = &self.bdf else { return Ok(()) };
        if !b.continues_at(t, tol) || b.t() != t {
            self.clear();
            return Ok(());
        }
        let mut f = vec![0.0; x.len()];
        ode.rhs(t, x, &mut f)?;
        stats.rhs += 1;
        // Written so that a NaN norm (a non-finite right-hand side) restarts too.
        if !(b.jump_norm(&f) <= JUMP_KEPT) {
            self.bdf = None;
            self.start_rhs = Some((t, x.to_vec(), f));
        }
        Ok(())
    }
}

/// The largest jump of the right-hand side, `||h (f_after - f_before)||_wrms`,
/// across which [`History::keep_across_jump`] keeps the solver: one local-error
/// tolerance of the next step. Measured on a lag driven by an extrapolated sine
/// (the test `bdf_goes_on_across_an_extrapolated_inputs_small_jumps_...`): with
/// jumps near the tolerance the kept solver is closer and three times cheaper
/// than restarting (0.43 rtol with 3,410 right-hand sides against 1.20 with
/// 9,633); with jumps a thousand times the tolerance, keeping it regardless would
/// cost more and err more than the restart (1.92 rtol with 2,717 against 0.88
/// with 1,702).
pub const JUMP_KEPT: f64 = 1.0;

/// The time resolution at `t`: steps and event locations finer than this are not resolved.
pub fn time_resolution(t: f64) -> f64 {
    1e-13 * t.abs().max(1.0)
}

/// The initial step (Hairer, Norsett, Wanner, *Solving ODEs I*, 2nd ed., section II.4,
/// "starting step size"); at most `span`.
#[allow(clippy::too_many_arguments)]
fn initial_step<O: Ode>(
    ode: &mut O,
    t: f64,
    x: &[f64],
    f0: &[f64],
    order: usize,
    tol: &Tolerances,
    span: f64,
    stats: &mut Stats,
) -> Result<f64, SolveError<O::Error>> {
    let n = x.len();
    let mut w = vec![0.0; n];
    tol.weights(x, x, &mut w);
    let d0 = wrms(x, &w);
    let d1 = wrms(f0, &w);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 }.min(span);
    let x1: Vec<f64> = x.iter().zip(f0).map(|(a, b)| a + h0 * b).collect();
    let mut f1 = vec![0.0; n];
    ode.rhs(t + h0, &x1, &mut f1)?;
    stats.rhs += 1;
    let df: Vec<f64> = f1.iter().zip(f0).map(|(a, b)| a - b).collect();
    let d2 = wrms(&df, &w) / h0;
    let h1 = if d1.max(d2) <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(1.0 / (order as f64 + 1.0))
    };
    Ok((100.0 * h0).min(h1).min(span).max(time_resolution(t)))
}

/// Integrate `ode` from `t0` to `t1` from the state `x` (updated in place) with
/// `method`, stopping early at the first state event (indicators `z0` at `t0`
/// changed sign; located by bisection on the dense output to
/// `event_tol`) or step event. `h_hint` is the first step to try (0: choose;
/// updated with the solver's next step; `rk45` only). Returns where it stopped and its time.
///
/// `bdf` goes on from `history` when that solver's last step covers `t0` (and
/// `x` is its value there), else it restarts at order 1; it leaves its solver in
/// `history` when it reached `t1`, and clears it at an event. With `past =
/// Some(limit)` it may step past `t1`, never past `limit` (`f64::INFINITY`: no
/// limit), and the state at `t1` is its dense output (CVODE's `CV_NORMAL`, as
/// fmpy runs it; `limit` is CVODE's stop time: an FMU told the run's stop time
/// is never evaluated after it); with `None` it lands on `t1` (for time events
/// and inputs that change at `t1`). `rk45` restarts at every call and
/// always lands on `t1`.
#[allow(clippy::too_many_arguments)]
pub fn integrate<O: Ode>(
    ode: &mut O,
    method: Method,
    tol: &Tolerances,
    t0: f64,
    t1: f64,
    x: &mut [f64],
    z0: &[f64],
    event_tol: f64,
    h_hint: &mut f64,
    stats: &mut Stats,
    history: &mut History,
    past: Option<f64>,
) -> Result<(f64, Stop), SolveError<O::Error>> {
    if t1 <= t0 {
        return Ok((t0, Stop::Reached));
    }
    // Without states there is no system to solve: step through time for the indicators
    // and step events with the explicit method (its error norm is zero).
    let method = if x.is_empty() { Method::Rk45 } else { method };
    let x0 = x.to_vec();
    match method {
        Method::Rk45 => {
            history.clear();
            let start = Start { t: t0, x: &x0, tol, hint: *h_hint, span: t1 - t0, f0: None };
            let mut s = dopri::Dopri::start(ode, &start, stats)?;
            let r = run(ode, &mut s, t0, t1, None, x, z0, event_tol, stats);
            *h_hint = s.h();
            r
        }
        Method::Bdf => {
            let known = history.start_rhs.take().filter(|(t, x, _)| *t == t0 && x[..] == x0[..]);
            let f0 = known.as_ref().map(|(_, _, f)| &f[..]);
            let mut s = match history.bdf.take() {
                Some(b) if b.continues_at(t0, tol) => b,
                _ => bdf::Bdf::start(ode, &Start { t: t0, x: &x0, tol, hint: 0.0, span: t1 - t0, f0 }, stats)?,
            };
            let r = run(ode, &mut s, t0, t1, past, x, z0, event_tol, stats)?;
            *h_hint = s.h();
            if matches!(r.1, Stop::Reached) {
                history.bdf = Some(s);
            }
            Ok(r)
        }
    }
}

/// Whether indicator value `z` is in the positive domain (FMI 2.0.4 section 3.1:
/// an event is the change of `z > 0` to `z <= 0` or back).
pub fn positive(z: f64) -> bool {
    z > 0.0
}

/// Step `s` from `t0` to `t1` (see [`integrate`]); a step in hand that already
/// reaches past `t0` (kept from the span before) is checked for events first.
#[allow(clippy::too_many_arguments)]
fn run<O: Ode, S: Stepper>(
    ode: &mut O,
    s: &mut S,
    t0: f64,
    t1: f64,
    past: Option<f64>,
    x: &mut [f64],
    z0: &[f64],
    event_tol: f64,
    stats: &mut Stats,
) -> Result<(f64, Stop), SolveError<O::Error>> {
    let nz = z0.len();
    let mut z = vec![0.0; nz];
    let stop = match past {
        None => Some(t1),
        Some(limit) if limit.is_finite() => Some(limit.max(t1)),
        Some(_) => None,
    };
    // The step in hand ends past t0: its completed_step was called in the span before.
    let mut in_hand = s.t() > t0;
    loop {
        if !in_hand && !s.step(ode, stop, stats)? {
            continue;
        }
        let tb = s.t();
        if nz > 0 {
            ode.indicators(tb, s.x(), &mut z)?;
            let changed = |z: &[f64]| (0..nz).find(|&j| positive(z[j]) != positive(z0[j]));
            if changed(&z).is_some() {
                // Bisection on the dense output: `lo` before every crossing, `hi` after one.
                let (mut lo, mut hi) = (s.t_old().max(t0), tb);
                let mut xm = vec![0.0; x.len()];
                let mut first = changed(&z).unwrap_or(0);
                while hi - lo > event_tol.max(time_resolution(hi)) {
                    let tm = 0.5 * (lo + hi);
                    s.dense(tm, &mut xm);
                    ode.indicators(tm, &xm, &mut z)?;
                    match changed(&z) {
                        Some(j) => {
                            hi = tm;
                            first = j;
                        }
                        None => lo = tm,
                    }
                }
                if hi > t1 {
                    // The crossing is after this span (a step past t1): the next span finds it.
                    s.dense(t1, x);
                    return Ok((t1, Stop::Reached));
                }
                if hi < tb {
                    s.dense(hi, x);
                } else {
                    x.copy_from_slice(s.x());
                }
                stats.state_events += 1;
                return Ok((hi, Stop::StateEvent { t: hi, indicator: first }));
            }
        }
        if !in_hand && ode.completed_step(tb, s.x())? {
            // A step event past t1 is taken at t1 (early, which an event allows).
            let te = tb.min(t1);
            s.dense(te, x);
            return Ok((te, Stop::StepEvent { t: te }));
        }
        in_hand = false;
        if tb >= t1 {
            s.dense(t1, x);
            return Ok((t1, Stop::Reached));
        }
    }
}

/// Where a solver starts: time, state, tolerances, the step to try first
/// (`hint`, 0: choose), the length of the span, and the right-hand side there
/// when it is known already (`f0`).
pub(crate) struct Start<'a> {
    pub t: f64,
    pub x: &'a [f64],
    pub tol: &'a Tolerances,
    pub hint: f64,
    pub span: f64,
    pub f0: Option<&'a [f64]>,
}

/// The first derivative at a restart and the first step: `hint` when positive
/// (at most `span`), else [`initial_step`] for a method of `order`.
fn restart<O: Ode>(ode: &mut O, s: &Start, order: usize, stats: &mut Stats) -> Result<(Vec<f64>, f64), SolveError<O::Error>> {
    let Start { t, x, tol, hint, span, f0 } = *s;
    let f0 = match f0 {
        Some(f) => f.to_vec(),
        None => {
            let mut f = vec![0.0; x.len()];
            ode.rhs(t, x, &mut f)?;
            stats.rhs += 1;
            f
        }
    };
    finite(t, &f0)?;
    let h = if hint > 0.0 { hint.min(span) } else { initial_step(ode, t, x, &f0, order, tol, span, stats)? };
    Ok((f0, h))
}

/// Check a right-hand side for non-finite values.
fn finite<E>(t: f64, v: &[f64]) -> Result<(), SolveError<E>> {
    match v.iter().position(|a| !a.is_finite()) {
        Some(state) => Err(SolveError::NonFinite { t, state }),
        None => Ok(()),
    }
}

#[cfg(test)]
pub(crate) mod test_models {
    //! Plain-Rust right-hand sides with closed forms, for the solver tests.
    use super::Ode;

    /// A model without a Jacobian of its own (the solver then takes forward
    /// differences): the right-hand side of the model it wraps.
    pub struct NoJacobian<O>(pub O);
    impl<O: Ode> Ode for NoJacobian<O> {
        type Error = O::Error;
        fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), O::Error> {
            self.0.rhs(t, x, dx)
        }
    }

    /// One state with `x' = f(x)`, no Jacobian, no indicators.
    pub struct Scalar(pub fn(f64) -> f64);
    impl Ode for Scalar {
        type Error = ();
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            dx[0] = (self.0)(x[0]);
            Ok(())
        }
    }

    /// `x' = 1` at `t = 0` and NaN after (its Jacobian 0): every step from 0 meets a NaN.
    pub struct NanAfterStart;
    impl Ode for NanAfterStart {
        type Error = ();
        fn rhs(&mut self, t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            dx[0] = if t > 0.0 { f64::NAN } else { 1.0 };
            Ok(())
        }
        fn jacobian(&mut self, _t: f64, _x: &[f64], j: &mut [f64]) -> Result<bool, ()> {
            j[0] = 0.0;
            Ok(true)
        }
    }

    /// `x' = -1e12` above 1 and `1e12` below: a relay held at `x = 1`, whose error
    /// estimate (about `h 1e12 / 1e-6` at rtol 1e-6) no step down to 1e-13 s passes.
    pub struct Relay;
    impl Ode for Relay {
        type Error = ();
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            dx[0] = if x[0] > 1.0 { -1e12 } else { 1e12 };
            Ok(())
        }
    }

    /// `x' = -k x` (Dahlquist's test equation), `x(t) = x0 exp(-k t)`; indicator `x - level`.
    pub struct Decay {
        pub k: f64,
        pub level: f64,
        pub rhs_calls: u64,
    }
    impl Ode for Decay {
        type Error = ();
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            self.rhs_calls += 1;
            dx[0] = -self.k * x[0];
            Ok(())
        }
        fn jacobian(&mut self, _t: f64, _x: &[f64], jac: &mut [f64]) -> Result<bool, ()> {
            jac[0] = -self.k;
            Ok(true)
        }
        fn indicators(&mut self, _t: f64, x: &[f64], z: &mut [f64]) -> Result<(), ()> {
            for v in z.iter_mut() {
                *v = x[0] - self.level;
            }
            Ok(())
        }
    }

    /// Free fall `h' = v, v' = g` with indicator `h`: the ball reaches the ground
    /// at `sqrt(2 h0 / -g)`.
    pub struct Fall {
        pub g: f64,
    }
    impl Ode for Fall {
        type Error = ();
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            dx[0] = x[1];
            dx[1] = self.g;
            Ok(())
        }
        fn indicators(&mut self, _t: f64, x: &[f64], z: &mut [f64]) -> Result<(), ()> {
            z[0] = x[0];
            Ok(())
        }
    }

    /// `x' = 1` (so `x(t) = x(0) + t`, which every Runge-Kutta step and the
    /// dense output give exactly: the error estimate is 0), indicator `x - level`;
    /// the times of every right-hand side and indicator evaluation are kept.
    pub struct Ramp {
        pub level: f64,
        pub rhs_times: Vec<f64>,
        pub indicator_times: Vec<f64>,
    }
    impl Ramp {
        pub fn new(level: f64) -> Ramp {
            Ramp { level, rhs_times: Vec::new(), indicator_times: Vec::new() }
        }
    }
    impl Ode for Ramp {
        type Error = ();
        fn rhs(&mut self, t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            self.rhs_times.push(t);
            dx[0] = 1.0;
            Ok(())
        }
        fn jacobian(&mut self, _t: f64, _x: &[f64], jac: &mut [f64]) -> Result<bool, ()> {
            jac[0] = 0.0;
            Ok(true)
        }
        fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), ()> {
            self.indicator_times.push(t);
            for v in z.iter_mut() {
                *v = x[0] - self.level;
            }
            Ok(())
        }
    }

    /// Van der Pol, `x0' = x1, x1' = mu (1 - x0^2) x1 - x0`, stiff for large `mu`.
    pub struct VanDerPol {
        pub mu: f64,
        pub rhs_calls: u64,
    }
    impl Ode for VanDerPol {
        type Error = ();
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            self.rhs_calls += 1;
            dx[0] = x[1];
            dx[1] = self.mu * (1.0 - x[0] * x[0]) * x[1] - x[0];
            Ok(())
        }
        fn jacobian(&mut self, _t: f64, x: &[f64], jac: &mut [f64]) -> Result<bool, ()> {
            // Column-major: d(x0')/dx0, d(x1')/dx0, d(x0')/dx1, d(x1')/dx1.
            jac.copy_from_slice(&[0.0, -2.0 * self.mu * x[0] * x[1] - 1.0, 1.0, self.mu * (1.0 - x[0] * x[0])]);
            Ok(true)
        }
        /// x0: its crossing of 0 in the jump from the right branch to the left.
        fn indicators(&mut self, _t: f64, x: &[f64], z: &mut [f64]) -> Result<(), ()> {
            z.copy_from_slice(&x[..z.len()]);
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::test_models::*;
    use super::*;

    fn tol(rtol: f64, atol: f64, n: usize) -> Tolerances {
        Tolerances { rtol, atol, nominals: vec![1.0; n] }
    }

    #[test]
    fn both_methods_meet_the_tolerance_on_dahlquist() {
        // x(t) = exp(-k t) (closed form).
        for m in [Method::Rk45, Method::Bdf] {
            // (rtol, the BDF's measured relative error at t = 5 s in rtol).
            for (rtol, bdf_measured) in [(1e-4, 3.0), (1e-6, 20.7), (1e-8, 5.4)] {
                let mut ode = Decay { k: 1.0, level: -1.0, rhs_calls: 0 };
                let mut x = [1.0];
                let (mut h, mut st) = (0.0, Stats::default());
                let (t, stop) = integrate(&mut ode, m, &tol(rtol, rtol * 1e-3, 1), 0.0, 5.0, &mut x, &[], 0.0, &mut h, &mut st, &mut History::default(), None).unwrap();
                assert_eq!((t, stop), (5.0, Stop::Reached));
                let exact = (-5.0f64).exp();
                let rel = (x[0] - exact).abs() / exact;
                // Dormand-Prince with local extrapolation keeps the global error near
                // rtol here (measured 1.7, 1.4, 1.2); the BDF's relative error at
                // atol = 1e-3 rtol, after its local errors relative to |x| added up over
                // five time constants, is a few to 20 rtol (the error relative to the
                // solution's scale 1 is 0.02-0.14 rtol).
                let bound = if m == Method::Rk45 { 3.0 } else { 3.0 * bdf_measured } * rtol;
                assert!(rel < bound, "{m:?} rtol {rtol}: relative error {rel:e} after {} steps", st.steps);
            }
        }
    }

    #[test]
    fn bdf_history_goes_on_across_spans_and_finds_an_event_past_a_span() {
        // x' = -x from 1 (x = exp(-t), closed form) over spans of 0.1 s with the
        // history kept and stepping past each span's end (free): the same steps as one
        // span 0..1 s, so the state at 1 s is the same, bit for bit, and the error at
        // every span end is within the tolerance (measured 0.61 rtol);
        // the indicator x - 1/2 crosses at t = ln 2 (closed form), inside a step that
        // may reach past 0.6 s: found in the span 0.6..0.7 s to the location tolerance.
        let rtol = 1e-6;
        let t = tol(rtol, rtol, 1);
        let mut one = Decay { k: 1.0, level: -1.0, rhs_calls: 0 };
        let (mut x1, mut h, mut st, mut hist) = ([1.0], 0.0, Stats::default(), History::default());
        integrate(&mut one, Method::Bdf, &t, 0.0, 1.0, &mut x1, &[], 0.0, &mut h, &mut st, &mut hist, Some(f64::INFINITY)).unwrap();
        let mut spans = Decay { k: 1.0, level: -1.0, rhs_calls: 0 };
        let (mut x, mut hist, mut st2) = ([1.0], History::default(), Stats::default());
        let mut worst = 0.0f64;
        for k in 0..10 {
            let (t0, t1) = (k as f64 * 0.1, (k + 1) as f64 * 0.1);
            let (tr, stop) = integrate(&mut spans, Method::Bdf, &t, t0, t1, &mut x, &[], 0.0, &mut h, &mut st2, &mut hist, Some(f64::INFINITY)).unwrap();
            assert_eq!((tr, stop), (t1, Stop::Reached));
            worst = worst.max((x[0] - (-t1).exp()).abs() / rtol);
        }
        assert!(hist.order().is_some_and(|q| q > 1), "the history was kept: {:?}", hist.order());
        assert_eq!(x[0].to_bits(), x1[0].to_bits(), "spans {} against one span {}", x[0], x1[0]);
        assert_eq!(spans.rhs_calls, one.rhs_calls);
        assert!(worst < 1.8, "worst error {worst} rtol");
        // The event.
        let mut ev = Decay { k: 1.0, level: 0.5, rhs_calls: 0 };
        let (mut x, mut hist, z0) = ([1.0], History::default(), [0.5]);
        let mut found = None;
        for k in 0..10 {
            let (t0, t1) = (k as f64 * 0.1, (k + 1) as f64 * 0.1);
            let (tr, stop) = integrate(&mut ev, Method::Bdf, &t, t0, t1, &mut x, &z0, 1e-12, &mut h, &mut st2, &mut hist, Some(f64::INFINITY)).unwrap();
            if let Stop::StateEvent { t: te, .. } = stop {
                found = Some((k, te, x[0]));
                break;
            }
            assert_eq!(tr, t1);
        }
        let (k, te, xe) = found.expect("the crossing was found");
        assert_eq!(k, 6, "in the span 0.6..0.7 s");
        assert!(te >= 2f64.ln() - 1e-5 && (te - 2f64.ln()).abs() < 1e-5, "event at {te}, exact ln 2");
        assert!(xe <= 0.5, "x = {xe} at the event");
        assert!(hist.order().is_none(), "the history is dropped at an event");
    }

    /// `ode` from `x0` over spans of `h` to `stop` as the model-exchange wrapper
    /// runs a unit without inputs (the history kept, stepping past each span's end):
    /// the states at the span ends (from t = 0), or up to the first state event
    /// (indicators `z0` at t = 0) and its time.
    fn spans<O: Ode>(ode: &mut O, m: Method, tol: &Tolerances, x0: &[f64], z0: &[f64], stop: f64, h: f64) -> (Vec<Vec<f64>>, Option<f64>) {
        let (out, event, _) = spans_counted(ode, m, tol, x0, z0, stop, h);
        (out, event)
    }

    /// [`spans`] with the solver's counters.
    fn spans_counted<O: Ode>(ode: &mut O, m: Method, tol: &Tolerances, x0: &[f64], z0: &[f64], stop: f64, h: f64) -> (Vec<Vec<f64>>, Option<f64>, Stats) {
        let mut x = x0.to_vec();
        let mut out = vec![x.clone()];
        let (mut hh, mut st, mut hist) = (0.0, Stats::default(), History::default());
        for k in 0..(stop / h).round() as usize {
            let (t0, t1) = (k as f64 * h, (k + 1) as f64 * h);
            let Ok((t, stop)) = integrate(ode, m, tol, t0, t1, &mut x, z0, 1e-12, &mut hh, &mut st, &mut hist, Some(f64::INFINITY)) else { panic!("failed at {t0}") };
            if matches!(stop, Stop::StateEvent { .. }) {
                return (out, Some(t), st);
            }
            out.push(x.clone());
        }
        (out, None, st)
    }

    /// The tolerances of a unit that sets only `rtol` (the default `atol`), nominals 1.
    fn default_tol(rtol: f64, n: usize) -> Tolerances {
        tol(rtol, ATOL_PER_RTOL * rtol, n)
    }

    #[test]
    fn bdf_at_the_default_atol_meets_10_rtol_on_dahlquist_at_every_communication_step() {
        // x' = -x, x(0) = 1: x = exp(-t) (closed form), 0..10 s, scale 1; the
        // history kept over spans of 1 ms to 10 s. Measured (the largest error
        // over all spans, in rtol): 2.07, 0.71, 1.78 at rtol 1e-4, 1e-6, 1e-8.
        for (rtol, measured) in [(1e-4, 2.07), (1e-6, 0.71), (1e-8, 1.78)] {
            for h in [1e-3, 1e-2, 0.1, 1.0, 10.0] {
                let mut ode = Decay { k: 1.0, level: -1.0, rhs_calls: 0 };
                let (x, _) = spans(&mut ode, Method::Bdf, &default_tol(rtol, 1), &[1.0], &[], 10.0, h);
                let err = x.iter().enumerate().map(|(i, x)| (x[0] - (-(i as f64) * h).exp()).abs()).fold(0.0, f64::max) / rtol;
                assert!(err < 3.0 * measured, "rtol {rtol:e}, spans of {h} s: error {err} rtol ({} right-hand sides)", ode.rhs_calls);
            }
        }
    }

    #[test]
    fn bdf_at_the_default_atol_meets_10_rtol_on_stiff_van_der_pol() {
        // mu = 1000, x(0) = (2, 0), 0..1000 s in spans of 10 s, rtol 1e-6: x0 against
        // a Dormand-Prince run at rtol 1e-12 on the same right-hand side (an explicit
        // method sharing no code with the BDF but the error norm; its 4.3 million
        // right-hand sides agree with fmpy's CVode at rtol 1e-12 on the Reference
        // VanDerPol: both give this BDF the same error at atol = rtol, 66.6 rtol before
        // this change), scale 2 (x0's amplitude). Measured 8.2 rtol, at t = 800 s where
        // the slow branch ends (and 80.8 with fmpy's atol = rtol).
        let rtol = 1e-6;
        let mut r = VanDerPol { mu: 1000.0, rhs_calls: 0 };
        let (reference, _) = spans(&mut r, Method::Rk45, &tol(1e-12, 1e-14, 2), &[2.0, 0.0], &[], 1000.0, 10.0);
        let mut ode = VanDerPol { mu: 1000.0, rhs_calls: 0 };
        let (x, _, st) = spans_counted(&mut ode, Method::Bdf, &default_tol(rtol, 2), &[2.0, 0.0], &[], 1000.0, 10.0);
        let err = x.iter().zip(&reference).map(|(a, b)| (a[0] - b[0]).abs()).fold(0.0, f64::max) / 2.0 / rtol;
        assert!(err < 10.0, "error {err} rtol of x0's scale ({} right-hand sides)", ode.rhs_calls);
        // And at its cost: every right-hand side counted; the measured cost (1,215
        // right-hand sides, 885 steps, 77 rejected, 20 Jacobians) may not grow by a
        // tenth (the Newton iteration, the refactorization and Jacobian ages, the
        // step and order choice are what keeps it at 1.6 times CVode's on the FMU).
        assert_eq!(st.rhs, ode.rhs_calls);
        assert!(st.rhs <= 1336 && st.steps <= 973 && st.jacobians <= 22, "{st:?} (measured 1,215 right-hand sides, 885 steps, 20 Jacobians)");
        // The jump (x0 crossing 0, located on the dense output) in spans of 1 s: the
        // reference at 807.0847 s, ours measured 2.67e-3 s early (3.3 rtol of the
        // time; 2.67e-2 s with atol = rtol). On an output grid through the jump the
        // error in x0 is this times x0' there (hundreds of rtol for both solvers).
        let mut r = VanDerPol { mu: 1000.0, rhs_calls: 0 };
        let (_, t_ref) = spans(&mut r, Method::Rk45, &tol(1e-12, 1e-14, 2), &[2.0, 0.0], &[2.0], 1000.0, 1.0);
        let mut ode = VanDerPol { mu: 1000.0, rhs_calls: 0 };
        let (_, t_jump) = spans(&mut ode, Method::Bdf, &default_tol(rtol, 2), &[2.0, 0.0], &[2.0], 1000.0, 1.0);
        let (t_ref, t_jump) = (t_ref.expect("the reference jumps"), t_jump.expect("the BDF run jumps"));
        assert!((t_jump - t_ref).abs() < 8e-3, "jump at {t_jump} s, reference {t_ref} s");
    }

    /// `x' = -k (x - u(t))` with an input `u` that is, on each span
    /// `t_n..t_n + H`, the quadratic extrapolation of `sin(w t)` from its
    /// values at `t_n`, `t_n - H`, `t_n - 2 H` (the master's `extrapolation =
    /// 2`): continuous inside a span, jumping at each `t_n` by the extrapolation
    /// error (about `H^3 w^3`).
    struct Lag {
        k: f64,
        /// This span's polynomial `u = c0 + c1 s + c2 s^2`, `s = t - t_n`.
        c: [f64; 3],
        t_n: f64,
        rhs_calls: u64,
    }
    impl Ode for Lag {
        type Error = ();
        fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            self.rhs_calls += 1;
            let s = t - self.t_n;
            dx[0] = -self.k * (x[0] - (self.c[0] + s * (self.c[1] + s * self.c[2])));
            Ok(())
        }
        fn jacobian(&mut self, _t: f64, _x: &[f64], jac: &mut [f64]) -> Result<bool, ()> {
            jac[0] = -self.k;
            Ok(true)
        }
    }

    /// The extrapolation polynomial of `src` at `t_n` from `t_n, t_n - H, t_n - 2 H`
    /// (Newton's backward form; lower order at the first spans).
    fn extrapolation(src: impl Fn(f64) -> f64, t_n: f64, h: f64, n: usize) -> [f64; 3] {
        let (y0, y1, y2) = (src(t_n), src(t_n - h), src(t_n - 2.0 * h));
        match n {
            0 => [y0, 0.0, 0.0],
            1 => [y0, (y0 - y1) / h, 0.0],
            _ => [y0, (3.0 * y0 - 4.0 * y1 + y2) / (2.0 * h), (y0 - 2.0 * y1 + y2) / (2.0 * h * h)],
        }
    }

    /// The exact solution of `x' = -k (x - c0 - c1 s - c2 s^2)` after `s` from `x0`
    /// (closed form: the particular solution `p(s) = c0 + c1 s + c2 s^2 - (c1 + 2 c2 s) / k
    /// + 2 c2 / k^2` plus `(x0 - p(0)) exp(-k s)`).
    fn lag_exact(k: f64, c: [f64; 3], x0: f64, s: f64) -> f64 {
        let p = |s: f64| c[0] + s * (c[1] + s * c[2]) - (c[1] + 2.0 * c[2] * s) / k + 2.0 * c[2] / (k * k);
        p(s) + (x0 - p(0.0)) * (-k * s).exp()
    }

    /// The lag over spans of `h` to `stop`, as the wrapper runs a unit with an
    /// extrapolated input (landing on each span's end; at each span start either
    /// [`History::keep_across_jump`] or a restart): the largest error at the span
    /// ends against the closed form, in rtol of the scale 1, the right-hand sides,
    /// and the span starts where the solver (re)started.
    fn lag_spans(rtol: f64, h: f64, stop: f64, keep: bool, step_at: Option<f64>) -> (f64, u64, Vec<f64>) {
        let k = 10.0;
        let src = |t: f64| (t).sin() + if step_at.is_some_and(|ts| t >= ts) { 0.5 } else { 0.0 };
        let tol = default_tol(rtol, 1);
        let mut ode = Lag { k, c: [0.0; 3], t_n: 0.0, rhs_calls: 0 };
        let (mut x, mut exact) = ([0.0], 0.0);
        let (mut hh, mut st, mut hist) = (0.0, Stats::default(), History::default());
        let (mut worst, mut restarts) = (0.0f64, Vec::new());
        for n in 0..(stop / h).round() as usize {
            let (t0, t1) = (n as f64 * h, (n + 1) as f64 * h);
            ode.c = extrapolation(src, t0, h, n);
            ode.t_n = t0;
            if hist.order().is_some() {
                if keep {
                    hist.keep_across_jump(&mut ode, t0, &x, &tol, &mut st).unwrap();
                } else {
                    hist.clear();
                }
            }
            if hist.order().is_none() {
                restarts.push(t0);
            }
            integrate(&mut ode, Method::Bdf, &tol, t0, t1, &mut x, &[], 0.0, &mut hh, &mut st, &mut hist, None).unwrap();
            // The counters count every right-hand side, the test of a jump's included.
            assert_eq!(st.rhs, ode.rhs_calls, "at t = {t1}");
            exact = lag_exact(k, ode.c, exact, h);
            worst = worst.max((x[0] - exact).abs() / rtol);
        }
        (worst, ode.rhs_calls, restarts)
    }

    #[test]
    fn bdf_goes_on_across_an_extrapolated_inputs_small_jumps_and_restarts_at_a_large_one() {
        // The lag x' = -10 (x - u) driven by the quadratic extrapolation of sin t over
        // spans of H (jumps of about H^3 at each span start), 0..10 s, rtol 1e-6,
        // against the closed form span by span (`lag_exact`), scale 1.
        //
        // H = 10 ms: jumps of about 1e-6, within the tolerance but where x is near
        // zero. Measured: kept, 0.432 rtol with 3,410 right-hand sides and 26
        // restarts (the first spans, where the extrapolation is of lower order, and
        // near the zeros of x, where the relative weights are largest); restarted at
        // every span, 1.198 rtol with 9,633.
        let (err, rhs, restarts) = lag_spans(1e-6, 1e-2, 10.0, true, None);
        let (err_restarted, rhs_restarted, all) = lag_spans(1e-6, 1e-2, 10.0, false, None);
        assert_eq!(all.len(), 1000);
        assert!(err < 1.3, "kept: error {err} rtol (measured 0.432)");
        assert!(err_restarted < 3.6, "restarted: error {err_restarted} rtol (measured 1.198)");
        assert!(restarts.len() < 78, "restarts at {restarts:?} (measured 26)");
        assert!((rhs as f64) < 0.45 * rhs_restarted as f64, "kept {rhs} right-hand sides, restarted {rhs_restarted} (measured 3,410 and 9,633)");
        // H = 0.1 s: jumps of about 1e-3, a thousand times the tolerance: a restart at
        // every span, from the right-hand side the test of the jump evaluated: the same
        // solution as restarting unconditionally, bit for bit, at the same cost.
        let (err, rhs, restarts) = lag_spans(1e-6, 0.1, 10.0, true, None);
        let (err_restarted, rhs_restarted, _) = lag_spans(1e-6, 0.1, 10.0, false, None);
        assert_eq!(restarts.len(), 100);
        assert_eq!(err.to_bits(), err_restarted.to_bits(), "{err} against {err_restarted} rtol (measured 0.881)");
        assert_eq!(rhs, rhs_restarted);
        // A step of 0.5 in the source at t = 5.005 s: the input jumps by 0.5 at the
        // span starting at 5.01 s, and the solver restarts there. Measured 0.562 rtol.
        let (err, _, restarts) = lag_spans(1e-6, 1e-2, 10.0, true, Some(5.005));
        assert!(restarts.iter().any(|&t| (t - 5.01).abs() < 1e-9), "restarts at {restarts:?}");
        assert!(err < 1.7, "with the step: error {err} rtol (measured 0.562)");
    }

    #[test]
    fn the_error_norm_is_cvodes_weighted_rms() {
        // Hand values: w_i = 1 / (atol nominal_i + rtol max(|x_i|, |y_i|)) (CVODE's
        // ewt), ||e|| = sqrt(sum (e_i w_i)^2 / n).
        let tol = Tolerances { rtol: 1e-3, atol: 1e-6, nominals: vec![1.0, 10.0] };
        let mut w = [0.0; 2];
        tol.weights(&[2.0, -3.0], &[1.0, 5.0], &mut w);
        assert_eq!(w, [1.0 / (1e-6 + 2e-3), 1.0 / (1e-5 + 5e-3)]);
        assert_eq!(wrms(&[3.0, 4.0], &[1.0, 0.5]), 6.5f64.sqrt());
        assert_eq!(wrms(&[], &[]), 0.0);
    }

    #[test]
    fn a_model_without_a_jacobian_gets_one_by_finite_differences() {
        // Stiff VanDerPol (mu = 1000) to 500 s, on the slow branch, with its analytic
        // Jacobian and without (the solver's forward differences): the same solution
        // to far inside the tolerance and the same steps. A solver that took a zero Jacobian would be a fixed-point iteration,
        // which diverges at these steps (h |lambda| >> 1).
        let tol = tol(1e-6, 1e-9, 2);
        let (mut xa, mut xf) = ([2.0, 0.0], [2.0, 0.0]);
        let (mut h, mut sa, mut sf) = (0.0, Stats::default(), Stats::default());
        let mut analytic = VanDerPol { mu: 1000.0, rhs_calls: 0 };
        integrate(&mut analytic, Method::Bdf, &tol, 0.0, 500.0, &mut xa, &[], 0.0, &mut h, &mut sa, &mut History::default(), None).unwrap();
        let mut fd = NoJacobian(VanDerPol { mu: 1000.0, rhs_calls: 0 });
        h = 0.0;
        integrate(&mut fd, Method::Bdf, &tol, 0.0, 500.0, &mut xf, &[], 0.0, &mut h, &mut sf, &mut History::default(), None).unwrap();
        // Measured: 127 steps each, x0 4.3e-13 apart (Newton's iterates differ only
        // by the Jacobian's error).
        assert!((xa[0] - xf[0]).abs() < 2e-12, "x0 {} against {}", xa[0], xf[0]);
        assert!(sf.steps <= sa.steps + 3, "steps {} with finite differences, {} analytic", sf.steps, sa.steps);
    }

    #[test]
    fn the_time_resolution_is_1e_13_relative_above_one_second() {
        // Hand values of `1e-13 max(1, |t|)`.
        assert_eq!(time_resolution(0.25), 1e-13);
        assert_eq!(time_resolution(-4.0), 4e-13);
        assert_eq!(time_resolution(1e4), 1e-13 * 1e4);
    }

    #[test]
    fn the_first_step_is_hairer_norsett_wanners_starting_step() {
        // HNW I, II.4: d0 = ||x0||, d1 = ||f0||, h0 = 0.01 d0 / d1 (1e-6 when either is
        // below 1e-5), d2 = ||f(x0 + h0 f0) - f0|| / h0, h1 = (0.01 / max(d1, d2))^(1 / (p + 1)),
        // h = min(100 h0, h1, span); the norm weighted by 1 / (atol + rtol |x0|).
        // Hand values for x' = -x from 1 (w = 1 / 1.001e-6): d0 = d1 = d2 = w, h0 = 0.01,
        // h1 = (0.01 / w)^(1/2) at order 1, (..)^(1/6) at order 5.
        let tol = tol(1e-6, 1e-9, 1);
        let w: f64 = 1.0 / (1e-9 + 1e-6);
        for (order, span, expected) in [(1, 10.0, (0.01 / w).sqrt()), (5, 10.0, (0.01 / w).powf(1.0 / 6.0)), (5, 1e-3, 1e-3)] {
            let mut ode = Decay { k: 1.0, level: -1.0, rhs_calls: 0 };
            let mut st = Stats::default();
            let h = initial_step(&mut ode, 0.0, &[1.0], &[-1.0], order, &tol, span, &mut st).unwrap();
            assert!((h - expected).abs() <= 1e-12 * expected, "order {order}, span {span}: h = {h:e}, by hand {expected:e}");
            assert_eq!((st.rhs, ode.rhs_calls), (1, 1), "one right-hand side, counted");
        }
        // x' = 1 from 0 (d0 = 0: h0 = 1e-6; d2 = 0; d1 = 1 / atol = 1e9): h1 = (1e-11)^(1/2),
        // below 100 h0 = 1e-4.
        let h = initial_step(&mut Scalar(|_| 1.0), 0.0, &[0.0], &[1.0], 1, &tol, 10.0, &mut Stats::default()).unwrap();
        assert!((h - 1e-11f64.sqrt()).abs() <= 1e-12 * h, "h = {h:e}");
        // x' = -1000 x from 1 at order 5: d0 / d1 = 1 / 1000, so 100 h0 = 1e-3 binds, below
        // h1 = (0.01 / (w 1e6))^(1/6) = 4.6e-3 (d2 = w k^2).
        let mut fast = Decay { k: 1000.0, level: -1.0, rhs_calls: 0 };
        let h = initial_step(&mut fast, 0.0, &[1.0], &[-1000.0], 5, &tol, 10.0, &mut Stats::default()).unwrap();
        assert!((h - 1e-3).abs() <= 1e-15, "h = {h:e}, by hand 1e-3");
        // x' = x^2 from 1 at order 1 (nonlinear, so the probe's direction shows): h0 =
        // 0.01, x1 = 1.01, d2 = w (1.01^2 - 1) / 0.01 = 2.01 w, h = (0.01 / (2.01 w))^(1/2).
        let h = initial_step(&mut Scalar(|x| x * x), 0.0, &[1.0], &[1.0], 1, &tol, 10.0, &mut Stats::default()).unwrap();
        let expected = (0.01 / (((1.01f64 * 1.01 - 1.0) / 0.01) * w)).sqrt();
        assert!((h - expected).abs() <= 1e-12 * expected, "h = {h:e}, by hand {expected:e}");
        // A right-hand side of zero: h1 = max(1e-3 h0, 1e-6) = 1e-6, below 100 h0.
        let h = initial_step(&mut Scalar(|_| 0.0), 0.0, &[1.0], &[0.0], 1, &tol, 10.0, &mut Stats::default()).unwrap();
        assert_eq!(h, 1e-6);
    }

    #[test]
    fn a_kept_solver_or_right_hand_side_is_used_only_where_it_holds() {
        // Decay over 0..1 s at rtol 1e-4 (the solver kept), then 1..2 s at rtol 1e-10:
        // other tolerances restart it, so the second span is bit for bit a fresh run.
        let run = |x: &mut [f64; 1], hist: &mut History, rtol: f64, t0: f64, t1: f64| {
            let mut ode = Decay { k: 1.0, level: -1.0, rhs_calls: 0 };
            let (mut h, mut st) = (0.0, Stats::default());
            integrate(&mut ode, Method::Bdf, &tol(rtol, 1e-3 * rtol, 1), t0, t1, x, &[], 0.0, &mut h, &mut st, hist, None).unwrap();
        };
        let (mut x, mut hist) = ([1.0], History::default());
        run(&mut x, &mut hist, 1e-4, 0.0, 1.0);
        assert!(hist.order().is_some());
        let mut fresh = x;
        run(&mut x, &mut hist, 1e-10, 1.0, 2.0);
        run(&mut fresh, &mut History::default(), 1e-10, 1.0, 2.0);
        assert_eq!(x[0].to_bits(), fresh[0].to_bits(), "{} against a fresh run's {}", x[0], fresh[0]);
        // The lag: a large jump at t = 1 s leaves the right-hand side there for the
        // restart; started from another state at that time, the solver evaluates its
        // own, so the span is bit for bit a fresh run from that state.
        let tol = default_tol(1e-6, 1);
        let mut ode = Lag { k: 10.0, c: [0.0; 3], t_n: 0.0, rhs_calls: 0 };
        let (mut x, mut h, mut st, mut hist) = ([0.0], 0.0, Stats::default(), History::default());
        integrate(&mut ode, Method::Bdf, &tol, 0.0, 1.0, &mut x, &[], 0.0, &mut h, &mut st, &mut hist, None).unwrap();
        ode.c = [1.0, 0.0, 0.0];
        ode.t_n = 1.0;
        hist.keep_across_jump(&mut ode, 1.0, &x, &tol, &mut st).unwrap();
        assert!(hist.order().is_none(), "a jump of 1 restarts");
        let mut moved = [x[0] + 0.5];
        let mut fresh = moved;
        integrate(&mut ode, Method::Bdf, &tol, 1.0, 2.0, &mut moved, &[], 0.0, &mut h, &mut st, &mut hist, None).unwrap();
        integrate(&mut ode, Method::Bdf, &tol, 1.0, 2.0, &mut fresh, &[], 0.0, &mut 0.0, &mut Stats::default(), &mut History::default(), None).unwrap();
        assert_eq!(moved[0].to_bits(), fresh[0].to_bits(), "{} against a fresh run's {}", moved[0], fresh[0]);
    }

    #[test]
    fn an_indicator_that_reaches_zero_and_stays_is_an_event() {
        // FMI 2.0.4 section 3.1: an event is z changing from z > 0 to z <= 0 (or back),
        // so an indicator z = max(0, 1 - t) that reaches 0 at t = 1 s and stays there
        // is an event at 1 s (located to the tolerance), although it never turns negative.
        assert!(!positive(0.0) && !positive(-0.0) && positive(f64::MIN_POSITIVE) && !positive(-1.0));
        struct Touch;
        impl Ode for Touch {
            type Error = ();
            fn rhs(&mut self, _t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
                dx[0] = 1.0;
                Ok(())
            }
            fn indicators(&mut self, t: f64, _x: &[f64], z: &mut [f64]) -> Result<(), ()> {
                z[0] = (1.0 - t).max(0.0);
                Ok(())
            }
        }
        for m in Method::ALL {
            let (mut x, mut h, mut st) = ([0.0], 0.0, Stats::default());
            let (t, stop) = integrate(&mut Touch, m, &tol(1e-8, 1e-8, 1), 0.0, 2.0, &mut x, &[1.0], 1e-12, &mut h, &mut st, &mut History::default(), None).unwrap();
            assert!(matches!(stop, Stop::StateEvent { indicator: 0, .. }) && (t - 1.0).abs() < 1e-11, "{m:?}: {stop:?} at {t}");
        }
    }

    #[test]
    fn each_method_is_read_back_from_its_name() {
        // The scenario's and the host protocol's spelling of a solver.
        for m in Method::ALL {
            assert_eq!(Method::parse(m.name()), Some(m));
        }
        assert_eq!(Method::Bdf.name(), "bdf");
        assert_eq!(Method::Rk45.name(), "rk45");
        assert_eq!(Method::parse("cvode"), None);
    }

    #[test]
    fn a_state_event_is_located_to_the_tolerance() {
        // h(t) = 1 + g t^2 / 2 reaches 0 at t* = sqrt(2 / 9.81) (closed form).
        let exact = (2.0f64 / 9.81).sqrt();
        for m in [Method::Rk45, Method::Bdf] {
            let mut ode = Fall { g: -9.81 };
            let mut x = [1.0, 0.0];
            let (mut h, mut st) = (0.0, Stats::default());
            let (t, stop) = integrate(&mut ode, m, &tol(1e-10, 1e-12, 2), 0.0, 1.0, &mut x, &[1.0], 1e-12, &mut h, &mut st, &mut History::default(), None).unwrap();
            assert!(matches!(stop, Stop::StateEvent { indicator: 0, .. }), "{m:?}: {stop:?}");
            assert!(t >= exact - 1e-9 && (t - exact).abs() < 1e-8, "{m:?}: event at {t}, exact {exact}");
            assert!(x[0] <= 0.0 && x[0].abs() < 1e-7, "{m:?}: h = {} at the event", x[0]);
        }
    }

    #[test]
    fn bdf_takes_far_fewer_steps_than_rk45_on_stiff_van_der_pol() {
        // mu = 1000, x(0) = (2, 0): the slow branch lasts about (3/2 - ln 2) mu = 807 s
        // (relaxation-oscillation asymptotics); at t = 500 s, x0 lies on it,
        // 1 < x0 < 2. An explicit method's steps are bounded by stability
        // (h < ~2.8 / |lambda|, lambda ~ -mu (x0^2 - 1) ~ -3000), a BDF's are not.
        let run = |m: Method| {
            let mut ode = VanDerPol { mu: 1000.0, rhs_calls: 0 };
            let mut x = [2.0, 0.0];
            let (mut h, mut st) = (0.0, Stats::default());
            integrate(&mut ode, m, &tol(1e-6, 1e-6, 2), 0.0, 500.0, &mut x, &[], 0.0, &mut h, &mut st, &mut History::default(), None).unwrap();
            (x, st)
        };
        let (xb, sb) = run(Method::Bdf);
        let (xr, sr) = run(Method::Rk45);
        assert!(xb[0] > 1.0 && xb[0] < 2.0, "{xb:?}");
        assert!((xb[0] - xr[0]).abs() < 1e-3, "bdf {xb:?} rk45 {xr:?}");
        assert!(sb.steps * 20 < sr.steps, "bdf {sb:?} rk45 {sr:?}");
    }

    #[test]
    fn a_non_finite_derivative_is_an_error_naming_the_state() {
        struct Bad;
        impl Ode for Bad {
            type Error = ();
            fn rhs(&mut self, t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
                dx[0] = 1.0;
                dx[1] = if t > 0.5 { f64::NAN } else { 1.0 };
                Ok(())
            }
        }
        for m in [Method::Rk45, Method::Bdf] {
            let mut x = [0.0, 0.0];
            let (mut h, mut st) = (0.0, Stats::default());
            let e = integrate(&mut Bad, m, &tol(1e-6, 1e-6, 2), 0.0, 1.0, &mut x, &[], 0.0, &mut h, &mut st, &mut History::default(), None).unwrap_err();
            assert!(matches!(e, SolveError::NonFinite { state: 1, t } if t > 0.5 && t <= 1.0), "{m:?}: {e:?}");
        }
    }

    #[test]
    fn the_event_bisection_stops_at_the_first_bracket_no_wider_than_the_tolerance() {
        // x = t crosses 0.3 inside one step [0, 1] (the hint 1 is taken: x' = 1 has
        // error estimate 0). Bisection by hand from [0, 1] with tolerance 2^-10:
        // ten halvings leave the bracket [307, 308] / 1024 (0.3 * 1024 = 307.2), whose
        // width 2^-10 is no longer above the tolerance, so the event is at 308 / 1024 =
        // 0.30078125 exactly; an eleventh halving would give 615 / 2048.
        let mut ode = Ramp::new(0.3);
        let mut x = [0.0];
        let (mut h, mut st) = (1.0, Stats::default());
        let tol_event = 2f64.powi(-10);
        let (t, stop) = integrate(&mut ode, Method::Rk45, &tol(1e-6, 1e-6, 1), 0.0, 1.0, &mut x, &[-0.3], tol_event, &mut h, &mut st, &mut History::default(), None).unwrap();
        assert_eq!(st.steps, 1, "one step over [0, 1]");
        assert_eq!(stop, Stop::StateEvent { t: 308.0 / 1024.0, indicator: 0 });
        assert_eq!(t, 308.0 / 1024.0);
        // The step's end and the ten bisection points, nothing else.
        assert_eq!(ode.indicator_times.len(), 11, "{:?}", ode.indicator_times);
    }

    #[test]
    fn indicators_are_evaluated_only_at_step_ends_and_bisection_points_and_only_if_there_are_any() {
        // The indicators at t0 are the caller's `z0`: the solver asks for them first at
        // its first step's end, never at t0 (a fresh solver starts there, nothing in
        // hand). A unit without indicators is never asked for them.
        for m in [Method::Rk45, Method::Bdf] {
            let mut ode = Ramp::new(10.0);
            let mut x = [0.0];
            let (mut h, mut st) = (0.0, Stats::default());
            integrate(&mut ode, m, &tol(1e-6, 1e-6, 1), 0.0, 1.0, &mut x, &[-10.0], 1e-12, &mut h, &mut st, &mut History::default(), None).unwrap();
            assert!(!ode.indicator_times.is_empty(), "{m:?}");
            assert!(ode.indicator_times.iter().all(|&t| t > 0.0), "{m:?}: indicators at {:?}", ode.indicator_times);
            // No crossing: one evaluation per accepted step.
            assert_eq!(ode.indicator_times.len() as u64, st.steps, "{m:?}");
            let mut none = Ramp::new(10.0);
            let mut x = [0.0];
            integrate(&mut none, m, &tol(1e-6, 1e-6, 1), 0.0, 1.0, &mut x, &[], 1e-12, &mut h, &mut st, &mut History::default(), None).unwrap();
            assert_eq!(none.indicator_times, Vec::<f64>::new(), "{m:?}: no indicators, none asked for");
            assert!((x[0] - 1.0).abs() < 1e-12, "{m:?}: x(1) = {}, exact 1", x[0]);
        }
    }

    #[test]
    fn a_bdf_stepping_past_the_span_end_never_evaluates_the_model_past_its_limit() {
        // `past = Some(limit)`: CVODE's stop time, after which the model is never
        // evaluated (an FMU told the run's stop time). x' = 1 (error estimate 0, so
        // the steps grow): free of a limit the BDF's step across t1 = 1 ends at
        // 1.2222 (measured, with `Some(f64::INFINITY)`: no limit); with the limit
        // 1.05 the last evaluation is at 1.05 (measured), the step landed on it.
        let limit = 1.05;
        let mut ode = Ramp::new(10.0);
        let mut x = [0.0];
        let (mut h, mut st) = (0.0, Stats::default());
        let (t, stop) = integrate(&mut ode, Method::Bdf, &tol(1e-6, 1e-6, 1), 0.0, 1.0, &mut x, &[], 0.0, &mut h, &mut st, &mut History::default(), Some(limit)).unwrap();
        assert_eq!((t, stop), (1.0, Stop::Reached));
        assert!((x[0] - 1.0).abs() < 1e-9, "x(1) = {}, exact 1", x[0]);
        let latest = ode.rhs_times.iter().cloned().fold(f64::MIN, f64::max);
        assert!(latest <= limit, "the model was evaluated at t = {latest}, past the limit {limit}");
        let mut free = Ramp::new(10.0);
        let mut x = [0.0];
        integrate(&mut free, Method::Bdf, &tol(1e-6, 1e-6, 1), 0.0, 1.0, &mut x, &[], 0.0, &mut h, &mut st, &mut History::default(), Some(f64::INFINITY)).unwrap();
        let latest_free = free.rhs_times.iter().cloned().fold(f64::MIN, f64::max);
        assert!(latest_free > limit, "without a limit the last step reaches {latest_free}, past 1.05");
    }

    #[test]
    fn a_span_that_lands_on_its_end_evaluates_the_model_only_inside_it() {
        // From t0 = 1 to t1 = 1.001, x' = 1 from x = 1: the starting step's probe
        // (HNW II.4: h0 = 0.01 |x| / |f| = 0.01, by hand) is capped at the span,
        // 0.001, and every stage of a step landing on t1 lies in [t0, t1]; the
        // model is evaluated nowhere else (a span of `t1 + t0` or `t1 / t0` would
        // probe at 1.01). x(1.001) = 1.001 (closed form, exact for any Runge-Kutta
        // step and the BDF's Newton iteration on a linear solution, to rounding).
        let (t0, t1) = (1.0, 1.001);
        for m in [Method::Rk45, Method::Bdf] {
            let mut ode = Ramp::new(10.0);
            let mut x = [1.0];
            let (mut h, mut st) = (0.0, Stats::default());
            let (t, stop) = integrate(&mut ode, m, &tol(1e-6, 1e-6, 1), t0, t1, &mut x, &[], 0.0, &mut h, &mut st, &mut History::default(), None).unwrap();
            assert_eq!((t, stop), (t1, Stop::Reached), "{m:?}");
            assert!((x[0] - 1.001).abs() < 1e-12, "{m:?}: x(t1) = {}", x[0]);
            assert!(ode.rhs_times.iter().all(|&t| (t0..=t1).contains(&t)), "{m:?}: evaluated at {:?}", ode.rhs_times);
        }
    }
}
