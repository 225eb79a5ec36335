//! Implicit integration of a mechanical system `M(q) q'' = f(t, q, q')` over
//! one macro step, to a tolerance.
//!
//! Method: TR-BDF2 (Bank et al. 1985; in the ESDIRK form of Hosea & Shampine,
//! "Analysis and implementation of TR-BDF2", Appl. Numer. Math. 20, 1996):
//! a trapezoidal stage to `t + gamma h` followed by a BDF2 stage to `t + h`,
//! `gamma = 2 - sqrt(2)`. Second order, L-stable, stiffly accurate, with an
//! embedded third-order solution for the local error estimate. Butcher tableau
//! (`d = gamma/2`, `w = sqrt(2)/4`):
//!
//! ```text
//!   0     |  0   0   0
//!   gamma |  d   d   0
//!   1     |  w   w   d
//!  -------+-------------
//!   b     |  w   w   d
//!   b^    | (1-w)/3  (3w+1)/3  d/3
//! ```
//!
//! The first stage is explicit and is the last stage of the previous step
//! (FSAL). Each implicit stage is solved in the *second-order form*: with
//! `Q = q_base + h d V` and `A = (V - v_base)/(h d)`, the unknown is the stage
//! velocity `V` only, and Newton's iteration matrix is the `n x n`
//! `M + h d C + (h d)^2 K`, where `K = d(M a - f)/dq` and `C = d(M a - f)/dv`
//! are the approximate stiffness and damping the system reports (from its
//! spring-damper force elements and linearised coupling forces). Stiff
//! linearised interface forces therefore enter the implicit solve
//! exactly as internal springs do.
//!
//! Error control: weighted RMS norm of the embedded difference over positions
//! and velocities with weights `atol + rtol |y|`, step factor
//! `0.9 err^(-1/3)` limited to `[0.2, 4]`; the last internal step lands
//! exactly on the macro step end, and the next macro step starts with the size
//! suggested after this one's first internal step (where a restarted input
//! polynomial puts the largest error). All integrator state (that step
//! size and counters) is plain serialisable data, so an FMU state
//! restore continues bit-identically.
//!
//! Architecture invariant: no knowledge of crank trains here; never panics on
//! finite input; a failure is returned as [`StepError`].

use super::jet::N;
use super::linalg::{mat_vec, LuK, MatK, VecK};
use serde::{Deserialize, Serialize};

/// What the integrator needs from a mechanical system with `n <= N` coordinates.
pub trait MechSystem<const K: usize = N> {
    /// Number of coordinates.
    fn n(&self) -> usize;
    /// At time `tau` (measured from the macro step start) and state `(q, v)`:
    /// the mass matrix `m`, the force vector `f` (applied minus velocity
    /// terms) and the approximate Jacobians `k = -df/dq`, `c = -df/dv` (may
    /// omit the small terms; they only steer Newton). `k` and `c` are needed
    /// only when `jacobian` is true (otherwise they may be left stale).
    fn eval(&mut self, tau: f64, q: &VecK<K>, v: &VecK<K>, jacobian: bool, out: &mut EvalK<K>) -> Result<(), String>;
    /// Quadrature hook: the last [`MechSystem::eval`] belonged to the final iterate of
    /// stage `stage` of the current attempt (0: the step start, 1: the trapezoidal stage
    /// at `gamma h`, 2: the BDF2 stage at `h`). A system integrating quadratures
    /// `w' = g(t, q, v)` records `g` there.
    fn stage_done(&mut self, _stage: usize) {}
    /// Quadrature hook: the attempt of size `h` was accepted. A system advances its
    /// quadratures by `h (b_1 g_0 + b_2 g_1 + b_3 g_2)` with the method's weights
    /// [`QUADRATURE_WEIGHTS`] (the Runge-Kutta rule of the augmented system), and the
    /// stage-2 value becomes the next step's stage 0 (first same as last).
    fn step_accepted(&mut self, _h: f64) {}
    /// Whether the BDF2 stage may start Newton's iteration from the trapezoidal stage's
    /// iteration matrix instead of assembling and factoring its own (both are `M + hd C +
    /// hd^2 K` at the same `hd`, the second at the state of `t + h` instead of `t + gamma
    /// h`): one Jacobian evaluation and one LU fewer per internal step, and a Newton that
    /// converges to the same tolerance from a matrix a stage older. If that Newton fails,
    /// the stage is solved again with its own matrix (so a stale matrix never rejects a
    /// step by itself). Off by default: it changes the arithmetic (not the bits of a
    /// system whose `M`, `C`, `K` are constant), so a system takes it only where its results
    /// were shown to move far below its tolerances.
    fn reuse_iteration_matrix(&self) -> bool {
        false
    }
}

/// The weights `b` of the three stages (at `0`, `gamma h`, `h`) for quadratures
/// integrated alongside (see [`MechSystem::step_accepted`]).
pub const QUADRATURE_WEIGHTS: [f64; 3] = [W, W, D];

/// [`MechSystem::step_accepted`] for quadratures recorded per stage in
/// `stages` (by [`MechSystem::stage_done`]): each `w` advances by
/// `h (b_1 g_0 + b_2 g_1 + b_3 g_2)`, and stage 2 becomes the next step's stage 0.
pub fn advance_quadratures<const Q: usize>(w: &mut [f64; Q], stages: &mut [[f64; Q]; 3], h: f64) {
    let b = QUADRATURE_WEIGHTS;
    for k in 0..Q {
        w[k] += h * (b[0] * stages[0][k] + b[1] * stages[1][k] + b[2] * stages[2][k]);
    }
    stages[0] = stages[2];
}

/// The output of [`MechSystem::eval`].
#[derive(Clone, Debug)]
pub struct EvalK<const K: usize> {
    pub m: MatK<K>,
    pub f: VecK<K>,
    pub k: MatK<K>,
    pub c: MatK<K>,
}

/// [`EvalK`] of the crank train's size.
pub type Eval = EvalK<N>;

impl<const K: usize> Default for EvalK<K> {
    fn default() -> Self {
        EvalK { m: [[0.0; K]; K], f: [0.0; K], k: [[0.0; K]; K], c: [[0.0; K]; K] }
    }
}

/// Tolerances and limits of the integrator.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Tolerances {
    pub rtol: f64,
    /// Absolute tolerance on positions (m or rad).
    pub atol_q: f64,
    /// Absolute tolerance on velocities (m/s or rad/s).
    pub atol_v: f64,
    /// Largest number of internal steps in one macro step.
    pub max_steps: u32,
}

/// Why an integration failed.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    /// The system evaluation failed (message from the system).
    System(String),
    /// The step size fell below the limit at `tau`.
    StepTooSmall { tau: f64, h: f64 },
    /// More than `max_steps` internal steps.
    TooManySteps { tau: f64, steps: u32 },
    /// The mass or iteration matrix is singular.
    Singular { tau: f64 },
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::System(s) => write!(f, "{s}"),
            StepError::StepTooSmall { tau, h } => write!(f, "internal step {h:e} s too small at {tau:e} s into the macro step"),
            StepError::TooManySteps { tau, steps } => write!(f, "more than {steps} internal steps (stopped {tau:e} s into the macro step)"),
            StepError::Singular { tau } => write!(f, "singular mass or iteration matrix {tau:e} s into the macro step"),
        }
    }
}

/// Counters of the last macro step (for diagnostics and snapshot tests).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Stats {
    pub steps: u32,
    pub rejected: u32,
    pub evaluations: u32,
    pub newton_iterations: u32,
    /// Iteration matrices assembled and factored.
    #[serde(default)]
    pub factorizations: u32,
    /// BDF2 stages solved again with their own matrix after the trapezoidal stage's did
    /// not converge ([`MechSystem::reuse_iteration_matrix`]).
    #[serde(default)]
    pub fresh_matrix_retries: u32,
}

/// The integrator's persistent state: the internal step size to try first in the next macro step.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TrBdf2 {
    pub h_next: f64,
    /// Contraction rate of Newton's iteration seen last (lets a stage stop after
    /// one iteration when the iteration is known to converge fast).
    pub newton_rate: f64,
    pub stats: Stats,
}

const SQRT2: f64 = std::f64::consts::SQRT_2;
const GAMMA: f64 = 2.0 - SQRT2;
const D: f64 = GAMMA / 2.0;
const W: f64 = SQRT2 / 4.0;
/// b - b^ (error weights of the three stages).
const E: [f64; 3] = [W - (1.0 - W) / 3.0, W - (3.0 * W + 1.0) / 3.0, D - D / 3.0];

/// Result of one attempted internal step.
struct Attempt<const K: usize> {
    q: VecK<K>,
    v: VecK<K>,
    a: VecK<K>,
    err: f64,
}

impl TrBdf2 {
    pub fn new(h0: f64) -> Self {
        TrBdf2 { h_next: h0, newton_rate: 1.0, stats: Stats::default() }
    }

    /// Advance `(q, v)` from `tau = 0` to `tau = big_h`.
    pub fn advance<const K: usize, S: MechSystem<K>>(&mut self, sys: &mut S, q: &mut VecK<K>, v: &mut VecK<K>, big_h: f64, tol: &Tolerances) -> Result<(), StepError> {
        self.advance_from(sys, q, v, None, big_h, tol)
    }

    /// [`TrBdf2::advance`], with the acceleration `M^-1 f` at `tau = 0` and `(q, v)`
    /// already known (`a0`, from an evaluation the caller did at the same state and
    /// inputs; the system's last evaluation must then be that one, for
    /// [`MechSystem::stage_done`]); `None` evaluates it.
    pub fn advance_from<const K: usize, S: MechSystem<K>>(&mut self, sys: &mut S, q: &mut VecK<K>, v: &mut VecK<K>, a0: Option<&VecK<K>>, big_h: f64, tol: &Tolerances) -> Result<(), StepError> {
        self.stats = Stats::default();
        let n = sys.n();
        if n == 0 || big_h <= 0.0 {
            return Ok(());
        }
        let mut ev = EvalK::<K>::default();
        let mut a = match a0 {
            Some(a0) => *a0,
            None => self.accel(sys, 0.0, q, v, &mut ev)?,
        };
        sys.stage_done(0);
        let mut tau = 0.0;
        let mut h = if self.h_next > 0.0 && self.h_next.is_finite() { self.h_next.min(big_h) } else { big_h };
        let h_min = 1e-14 * big_h.max(1e-6);
        // The next macro step starts with the size the controller suggested after this
        // one's *first* internal step, not after its last: the inputs' polynomials and
        // the interface linearisation restart at every macro step, so the first internal
        // step carries the largest error (the E6 coupled run, measured: carrying the last
        // step's suggestion over rejected the first attempt of nearly every macro step,
        // 1.2 rejections per macro step, with the carried size growing meanwhile).
        let mut first_suggestion = h;
        loop {
            let remaining = big_h - tau;
            let last = h >= remaining * (1.0 - 1e-3);
            let h_try = if last { remaining } else { h };
            if self.stats.steps + self.stats.rejected >= tol.max_steps {
                return Err(StepError::TooManySteps { tau, steps: tol.max_steps });
            }
            match self.attempt(sys, tau, h_try, q, v, &a, tol, &mut ev) {
                Ok(att) if att.err <= 1.0 => {
                    self.stats.steps += 1;
                    sys.step_accepted(h_try);
                    *q = att.q;
                    *v = att.v;
                    a = att.a;
                    let fac = if att.err > 0.0 { (0.9 * att.err.powf(-1.0 / 3.0)).clamp(0.2, 4.0) } else { 4.0 };
                    // a last step cut short to land on the macro step end keeps the longer suggestion
                    let h_new = h_try * fac;
                    h = if last && h_try < h { h_new.max(h) } else { h_new };
                    if self.stats.steps == 1 {
                        first_suggestion = h;
                    }
                    if last {
                        self.h_next = first_suggestion;
                        return Ok(());
                    }
                    tau += h_try;
                }
                Ok(att) => {
                    self.stats.rejected += 1;
                    h = h_try * (0.9 * att.err.powf(-1.0 / 3.0)).clamp(0.2, 0.9);
                }
                Err(AttemptFail::Newton) => {
                    self.stats.rejected += 1;
                    h = h_try * 0.25;
                }
                Err(AttemptFail::Fatal(e)) => return Err(e),
            }
            if h < h_min {
                return Err(StepError::StepTooSmall { tau, h });
            }
        }
    }

    /// Acceleration `M^-1 f` at a state.
    fn accel<const K: usize, S: MechSystem<K>>(&mut self, sys: &mut S, tau: f64, q: &VecK<K>, v: &VecK<K>, ev: &mut EvalK<K>) -> Result<VecK<K>, StepError> {
        sys.eval(tau, q, v, false, ev).map_err(StepError::System)?;
        self.stats.evaluations += 1;
        let lu = LuK::factor(&ev.m, sys.n()).map_err(|_| StepError::Singular { tau })?;
        Ok(lu.solve(&ev.f))
    }

    /// One TR-BDF2 step of size `h` from `(q0, v0)` with acceleration `a0` at `tau`.
    #[allow(clippy::too_many_arguments)]
    fn attempt<const K: usize, S: MechSystem<K>>(
        &mut self,
        sys: &mut S,
        tau: f64,
        h: f64,
        q0: &VecK<K>,
        v0: &VecK<K>,
        a0: &VecK<K>,
        tol: &Tolerances,
        ev: &mut EvalK<K>,
    ) -> Result<Attempt<K>, AttemptFail> {
        let n = sys.n();
        let hd = h * D;
        // stage 2: trapezoidal to tau + gamma h
        let mut qb = [0.0; K];
        let mut vb = [0.0; K];
        let mut vp = [0.0; K];
        for i in 0..n {
            qb[i] = q0[i] + h * D * v0[i];
            vb[i] = v0[i] + h * D * a0[i];
            vp[i] = v0[i] + GAMMA * h * a0[i];
        }
        let mut lu = None;
        let (v2, a2) = self.stage(sys, tau + GAMMA * h, &qb, &vb, vp, hd, tol, ev, &mut lu)?;
        sys.stage_done(1);
        // stage 3: BDF2 to tau + h (from stage 2's iteration matrix if the system takes it)
        for i in 0..n {
            qb[i] = q0[i] + h * W * (v0[i] + v2[i]);
            vb[i] = v0[i] + h * W * (a0[i] + a2[i]);
            vp[i] = v2[i] + (1.0 - GAMMA) * h * a2[i];
        }
        let reused = sys.reuse_iteration_matrix() && lu.is_some();
        if !reused {
            lu = None;
        }
        let (v3, a3) = match self.stage(sys, tau + h, &qb, &vb, vp, hd, tol, ev, &mut lu) {
            Err(AttemptFail::Newton) if reused => {
                // the older matrix did not converge: this stage's own
                self.stats.fresh_matrix_retries += 1;
                lu = None;
                self.stage(sys, tau + h, &qb, &vb, vp, hd, tol, ev, &mut lu)?
            }
            r => r?,
        };
        sys.stage_done(2);
        let mut q1 = [0.0; K];
        for i in 0..n {
            q1[i] = qb[i] + hd * v3[i];
        }
        // embedded error estimate h * sum (b - b^)_j K_j over positions and velocities
        let mut s = 0.0;
        for i in 0..n {
            let eq = h * (E[0] * v0[i] + E[1] * v2[i] + E[2] * v3[i]);
            let evv = h * (E[0] * a0[i] + E[1] * a2[i] + E[2] * a3[i]);
            let wq = tol.atol_q + tol.rtol * q0[i].abs().max(q1[i].abs());
            let wv = tol.atol_v + tol.rtol * v0[i].abs().max(v3[i].abs());
            s += (eq / wq).powi(2) + (evv / wv).powi(2);
        }
        let err = (s / (2 * n) as f64).sqrt();
        if !err.is_finite() {
            return Err(AttemptFail::Newton);
        }
        Ok(Attempt { q: q1, v: v3, a: a3, err })
    }

    /// Solve one implicit stage for its velocity `V` (Newton, iteration matrix
    /// `M + hd C + hd^2 K` from the first evaluation, or `lu` if it holds one already;
    /// `lu` then holds the matrix used). Returns `(V, A)`.
    #[allow(clippy::too_many_arguments)]
    fn stage<const K: usize, S: MechSystem<K>>(
        &mut self,
        sys: &mut S,
        t: f64,
        qb: &VecK<K>,
        vb: &VecK<K>,
        mut vs: VecK<K>,
        hd: f64,
        tol: &Tolerances,
        ev: &mut EvalK<K>,
        lu: &mut Option<LuK<K>>,
    ) -> Result<(VecK<K>, VecK<K>), AttemptFail> {
        let n = sys.n();
        let mut prev_norm = f64::INFINITY;
        for iter in 0..8 {
            let mut qs = [0.0; K];
            for i in 0..n {
                qs[i] = qb[i] + hd * vs[i];
            }
            sys.eval(t, &qs, &vs, lu.is_none(), ev).map_err(|e| AttemptFail::Fatal(StepError::System(e)))?;
            self.stats.evaluations += 1;
            self.stats.newton_iterations += 1;
            let mut dv = [0.0; K];
            for i in 0..n {
                dv[i] = vs[i] - vb[i];
            }
            let mdv = mat_vec(&ev.m, &dv, n);
            let mut r = [0.0; K];
            for i in 0..n {
                r[i] = -(mdv[i] - hd * ev.f[i]);
            }
            if lu.is_none() {
                let mut j = [[0.0; K]; K];
                for i in 0..n {
                    for k in 0..n {
                        j[i][k] = ev.m[i][k] + hd * ev.c[i][k] + hd * hd * ev.k[i][k];
                    }
                }
                *lu = Some(LuK::factor(&j, n).map_err(|_| AttemptFail::Fatal(StepError::Singular { tau: t }))?);
                self.stats.factorizations += 1;
            }
            let delta = lu.as_ref().expect("factored above").solve(&r);
            let mut s = 0.0;
            for i in 0..n {
                vs[i] += delta[i];
                let wq = tol.atol_q + tol.rtol * qs[i].abs();
                let wv = tol.atol_v + tol.rtol * vs[i].abs();
                s += (hd * delta[i] / wq).powi(2) + (delta[i] / wv).powi(2);
            }
            let norm = (s / (2 * n) as f64).sqrt();
            if !norm.is_finite() || norm > 2.0 * prev_norm && norm > 1.0 {
                return Err(AttemptFail::Newton);
            }
            // stop when the remaining error, estimated from the contraction rate
            // (Hairer & Wanner II, sec. IV.8: eta = rate / (1 - rate)), is small
            let done = if iter == 0 {
                let eta = self.newton_rate.max(1e-2);
                norm < 1e-3 || (eta < 0.5 && eta / (1.0 - eta) * norm < 0.05)
            } else {
                let rate = norm / prev_norm;
                self.newton_rate = rate;
                norm < 1e-3 || (rate < 0.9 && rate / (1.0 - rate) * norm < 0.05)
            };
            prev_norm = norm;
            if done {
                let mut a = [0.0; K];
                for i in 0..n {
                    a[i] = (vs[i] - vb[i]) / hd;
                }
                return Ok((vs, a));
            }
        }
        Err(AttemptFail::Newton)
    }
}

enum AttemptFail {
    Newton,
    Fatal(StepError),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::linalg::Vec7;

    /// Linear oscillator `m x'' + c x' + k x = F cos(W t)` (one coordinate).
    struct Osc {
        m: f64,
        c: f64,
        k: f64,
        f: f64,
        w: f64,
    }
    impl MechSystem for Osc {
        fn n(&self) -> usize {
            1
        }
        fn eval(&mut self, t: f64, q: &Vec7, v: &Vec7, _jacobian: bool, out: &mut Eval) -> Result<(), String> {
            out.m[0][0] = self.m;
            out.f[0] = self.f * (self.w * t).cos() - self.c * v[0] - self.k * q[0];
            out.k[0][0] = self.k;
            out.c[0][0] = self.c;
            Ok(())
        }
    }

    /// A system with [`MechSystem::reuse_iteration_matrix`] switched on or off.
    struct Reusing<S>(S, bool);
    impl<S: MechSystem> MechSystem for Reusing<S> {
        fn n(&self) -> usize {
            self.0.n()
        }
        fn eval(&mut self, t: f64, q: &Vec7, v: &Vec7, jacobian: bool, out: &mut Eval) -> Result<(), String> {
            self.0.eval(t, q, v, jacobian, out)
        }
        fn reuse_iteration_matrix(&self) -> bool {
            self.1
        }
    }

    /// The plane pendulum `l theta'' = -g sin theta` (`k` its linearisation `g cos theta`).
    struct Pendulum {
        g_over_l: f64,
    }
    impl MechSystem for Pendulum {
        fn n(&self) -> usize {
            1
        }
        fn eval(&mut self, _t: f64, q: &Vec7, _v: &Vec7, _jacobian: bool, out: &mut Eval) -> Result<(), String> {
            out.m[0][0] = 1.0;
            out.f[0] = -self.g_over_l * q[0].sin();
            out.k[0][0] = self.g_over_l * q[0].cos();
            out.c[0][0] = 0.0;
            Ok(())
        }
    }

    #[test]
    fn with_constant_matrices_the_reused_iteration_matrix_gives_the_same_bits_with_half_the_factorizations() {
        // M, C, K constant: the BDF2 stage's own matrix is the trapezoidal stage's, bit for
        // bit, so reusing it changes no result; it is factored once per internal step
        // instead of twice (the count of stages is the independent figure: 2 per attempt)
        let run = |reuse: bool| {
            let mut sys = Reusing(Osc { m: 1.0, c: 0.4, k: 4.0, f: 1.0, w: 3.0 }, reuse);
            let mut it = TrBdf2::new(1e-3);
            let (mut q, mut v) = ([0.0; N], [0.0; N]);
            it.advance(&mut sys, &mut q, &mut v, 5.0, &tol(1e-8)).unwrap();
            (q[0].to_bits(), v[0].to_bits(), it.stats)
        };
        let (own, reused) = (run(false), run(true));
        assert_eq!((own.0, own.1), (reused.0, reused.1));
        let attempts = own.2.steps + own.2.rejected;
        assert_eq!(own.2.factorizations, 2 * attempts);
        assert_eq!(reused.2.factorizations, attempts);
        assert_eq!(reused.2.newton_iterations, own.2.newton_iterations);
        assert_eq!(reused.2.fresh_matrix_retries, 0);
    }

    #[test]
    fn a_reused_iteration_matrix_keeps_a_nonlinear_pendulum_at_its_tolerance_without_more_newton_iterations() {
        // theta'' = -sin theta from theta = 2 rad at rest (nonlinear: K = cos theta changes
        // sign over the swing); reference: classical RK4 with 1e6 steps over the 5 s,
        // written here independently of the integrator (its error ~h^4 ~ 1e-22, nil)
        let rk4 = {
            let f = |y: [f64; 2]| [y[1], -y[0].sin()];
            let (mut y, steps) = ([2.0f64, 0.0], 1_000_000);
            let h = 5.0 / steps as f64;
            for _ in 0..steps {
                let k1 = f(y);
                let k2 = f([y[0] + 0.5 * h * k1[0], y[1] + 0.5 * h * k1[1]]);
                let k3 = f([y[0] + 0.5 * h * k2[0], y[1] + 0.5 * h * k2[1]]);
                let k4 = f([y[0] + h * k3[0], y[1] + h * k3[1]]);
                for i in 0..2 {
                    y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
            y
        };
        let run = |reuse: bool| {
            let mut sys = Reusing(Pendulum { g_over_l: 1.0 }, reuse);
            let mut it = TrBdf2::new(1e-3);
            let (mut q, mut v) = ([0.0; N], [0.0; N]);
            q[0] = 2.0;
            let mut newton = 0;
            let mut factored = 0;
            // macro steps of 0.01 s, as a master would call
            for _ in 0..500 {
                it.advance(&mut sys, &mut q, &mut v, 0.01, &tol(1e-7)).unwrap();
                newton += it.stats.newton_iterations;
                factored += it.stats.factorizations;
            }
            (q[0], v[0], newton, factored)
        };
        let (own, reused) = (run(false), run(true));
        let err = |r: &(f64, f64, u32, u32)| (r.0 - rk4[0]).abs().max((r.1 - rk4[1]).abs());
        println!("own matrix: error {:e}, {} Newton iterations, {} factorizations; reused: error {:e}, {}, {}; difference {:e}", err(&own), own.2, own.3, err(&reused), reused.2, reused.3, (own.0 - reused.0).abs());
        // measured: own matrix 7.738e-6, reused 7.738e-6 (the global error at rtol 1e-7 over 5 s)
        assert!(err(&own) < 2.4e-5 && err(&reused) < 2.4e-5, "errors {} and {}", err(&own), err(&reused));
        // the two differ by far less than either's error (measured 3.2e-13); Newton needs no
        // more iterations (measured: 1742 both) and factors half as often (503 against 1006)
        assert!((own.0 - reused.0).abs() < 1e-12, "{} vs {}", own.0, reused.0);
        assert!(reused.2 <= own.2, "Newton iterations {} reused vs {} own", reused.2, own.2);
        assert!(2 * reused.3 <= own.3, "factorizations {} reused vs {} own", reused.3, own.3);
    }

    fn tol(rtol: f64) -> Tolerances {
        Tolerances { rtol, atol_q: rtol, atol_v: rtol, max_steps: 1_000_000 }
    }

    #[test]
    fn tableau_order_conditions() {
        // TR-BDF2 is second order with a third-order embedded solution:
        // sum b = 1, sum b c = 1/2; for b^ also sum b^ c^2 = 1/3 (Hosea & Shampine 1996)
        let c = [0.0, GAMMA, 1.0];
        let b = [W, W, D];
        let bh = [(1.0 - W) / 3.0, (3.0 * W + 1.0) / 3.0, D / 3.0];
        let dot = |x: &[f64; 3], y: &[f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
        assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!((dot(&b, &c) - 0.5).abs() < 1e-15);
        assert!((bh.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!((dot(&bh, &c) - 0.5).abs() < 1e-15);
        assert!((dot(&bh, &[0.0, GAMMA * GAMMA, 1.0]) - 1.0 / 3.0).abs() < 1e-15);
        // stage rows sum to c (row 2: d + d = gamma; row 3: w + w + d = 1)
        assert!((2.0 * D - GAMMA).abs() < 1e-15 && (2.0 * W + D - 1.0).abs() < 1e-15);
    }

    #[test]
    fn free_oscillator_matches_cosine_to_tolerance() {
        // x'' = -x, x(0) = 1: exact x = cos t (closed form)
        let mut sys = Osc { m: 1.0, c: 0.0, k: 1.0, f: 0.0, w: 0.0 };
        let mut it = TrBdf2::new(1e-3);
        let (mut q, mut v) = ([0.0; N], [0.0; N]);
        q[0] = 1.0;
        let t = 10.0;
        it.advance(&mut sys, &mut q, &mut v, t, &tol(1e-9)).unwrap();
        // global error over ~1.6 periods at rtol 1e-9: allow 1e-5
        assert!((q[0] - t.cos()).abs() < 1e-5, "x = {} vs {}", q[0], t.cos());
        assert!((v[0] + t.sin()).abs() < 1e-5);
    }

    #[test]
    fn fixed_steps_converge_with_order_two() {
        // global error of x'' = -x over [0, 1] with fixed steps h and h/2: ratio -> 2^2
        let run = |steps: usize| {
            let mut sys = Osc { m: 1.0, c: 0.0, k: 1.0, f: 0.0, w: 0.0 };
            let mut it = TrBdf2::new(1.0);
            let (mut q, mut v) = ([0.0; N], [0.0; N]);
            q[0] = 1.0;
            let loose = Tolerances { rtol: 1e9, atol_q: 1e9, atol_v: 1e9, max_steps: 10 };
            for _ in 0..steps {
                it.h_next = 1.0;
                it.advance(&mut sys, &mut q, &mut v, 1.0 / steps as f64, &loose).unwrap();
            }
            (q[0] - 1f64.cos()).abs()
        };
        let (e1, e2) = (run(20), run(40));
        let order = (e1 / e2).log2();
        assert!((order - 2.0).abs() < 0.1, "observed order {order}");
    }

    #[test]
    fn stiff_damper_is_stable_at_large_steps() {
        // m = 1, c = 1e7, k = 2e9 (film-like): explicit methods need h < ~1e-7.
        // L-stability: a step of 1e-4 s must decay, not blow up; exact solution -> 0.
        let mut sys = Osc { m: 1.0, c: 1.2e7, k: 2e9, f: 0.0, w: 0.0 };
        let mut it = TrBdf2::new(1e-4);
        let (mut q, mut v) = ([0.0; N], [0.0; N]);
        q[0] = 1e-6;
        let loose = Tolerances { rtol: 1e9, atol_q: 1e9, atol_v: 1e9, max_steps: 10 };
        for _ in 0..10 {
            it.h_next = 1e-4;
            it.advance(&mut sys, &mut q, &mut v, 1e-4, &loose).unwrap();
        }
        // exact: q = q0 (s2 e^(s1 t) - s1 e^(s2 t)) / (s2 - s1), s = -c/2 +- sqrt(c^2/4 - k);
        // the fast root is ~ -1.2e7 1/s (h s = -1200), the slow one ~ -k/c
        let disc = (1.2e7f64 * 1.2e7 / 4.0 - 2e9).sqrt();
        let (s1, s2) = (-6e6 + disc, -6e6 - disc);
        let t = 1e-3;
        let exact = 1e-6 * (s2 * (s1 * t).exp() - s1 * (s2 * t).exp()) / (s2 - s1);
        assert!((q[0] - exact).abs() < 1e-3 * 1e-6, "q {} vs {}", q[0], exact);
        assert!(v[0].abs() < 1e-3, "v {}", v[0]);
    }

    #[test]
    fn forced_damped_oscillator_steady_state() {
        // x'' + 0.4 x' + 4 x = cos(3 t): steady amplitude 1/sqrt((4-9)^2 + (1.2)^2)
        // (textbook frequency response); transients decay like exp(-0.2 t)
        let mut sys = Osc { m: 1.0, c: 0.4, k: 4.0, f: 1.0, w: 3.0 };
        let mut it = TrBdf2::new(1e-3);
        let (mut q, mut v) = ([0.0; N], [0.0; N]);
        // the system's time is measured from the macro step start: step in one go
        it.advance(&mut sys, &mut q, &mut v, 100.0, &tol(1e-10)).unwrap();
        let amp = 1.0 / ((4.0f64 - 9.0).powi(2) + 1.2f64.powi(2)).sqrt();
        let phase = (1.2f64).atan2(4.0 - 9.0);
        let exact = amp * (3.0 * 100.0 - phase).cos();
        assert!((q[0] - exact).abs() < 1e-6, "{} vs {}", q[0], exact);
    }
}
