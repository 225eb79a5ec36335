//! Variable-order (1..5), quasi-constant-step BDF (`solver = "bdf"`, the
//! default), the method of CVODE (Hindmarsh et al., *SUNDIALS*, ACM TOMS 31,
//! 2005; the CVODE user guide's "Mathematical considerations") in the
//! backward-difference form of Shampine and Reichelt's ode15s and SciPy's `BDF`
//! (Shampine, Reichelt, *The MATLAB ODE Suite*, SIAM J. Sci. Comput. 18, 1997):
//! the history is the array `D` of the backward differences of the
//! interpolation polynomial through the last `order + 1` points at the
//! constant spacing `h`; a step-size change re-represents that polynomial at the
//! new spacing (`change_d`), and the polynomial is the dense output.
//!
//! CVODE's choices, kept here because they are what makes its cost and
//! accuracy (`book/src/explanation/model-exchange-solver.md` has the measurements against fmpy's CVODE):
//! - the local error test `||e||_wrms <= 1` with the BDF error constant
//!   `1/(q+1)` times the corrector-minus-predictor difference, and the step
//!   and order chosen with CVODE's bias factors (6 at orders `q` and `q - 1`,
//!   10 at `q + 1`, i.e. aiming at a sixth of the tolerance), no change unless the step
//!   grows by 1.5, at most tenfold;
//! - a new step size or order only after `q + 1` steps at the current order
//!   (CVODE's `qwait`), so `D` is rescaled rarely, counted across the step
//!   changes of failed attempts, and no change on the step after a failure
//!   (CVODE's `etamax = 1`); the last correction is rescaled with `D` (as
//!   `h^(q+1)`, CVODE's `cquot`) for the order-increase estimate. Counting from
//!   the last change of step (SciPy's `n_equal_steps`) let a run of failures at
//!   order 5 shrink the step on VanDerPol's smooth slow branch from 27 s to 2 ms
//!   (mu = 1000, rtol 1e-6, atol 1e-9): order 5 kept while no `q + 1` equal steps
//!   came; counted per order, 1,215 right-hand sides instead of 1,407 there;
//! - Newton with CVODE's convergence test (the estimated iteration error times the
//!   error constant below 0.1, with the convergence rate kept across steps, so a
//!   step usually costs one right-hand side), at most 3 iterations, divergence when
//!   a correction doubles; the iteration matrix `I - c J` re-factorized when `c`
//!   moved by 30 % or after 20 steps (with the correction scaled by
//!   `2 / (1 + c / c_lu)` in between, as CVODE does), the Jacobian (the model's
//!   directional derivatives or forward differences) re-evaluated after 50 steps or
//!   when Newton fails with an old one.
//!
//! The solver is a value ([`Bdf`], `Clone`): the wrapper keeps it across
//! communication points (the history, order, step, Jacobian and its LU, the
//! convergence rate) and saves it with the FMU state, so a rollback restores it
//! bit for bit. Hand-written rather than SUNDIALS' CVODE through FFI or diffsol:
//! neither lets its whole state be copied and restored (CVODE's memory block is
//! private, `cvode_impl.h`; diffsol's BDF state is not its whole solver), which
//! an exact rollback needs; and every model call here is a `&mut` FMU call that
//! may fail with an FMI status.
//!
//! Architecture invariant: pure; every model call goes through [`Ode`].

use super::{finite, restart, time_resolution, wrms, Ode, SolveError, Start, Stats, Stepper, Tolerances};
use nalgebra::{DMatrix, DVector};

pub(crate) const MAX_ORDER: usize = 5;
/// Newton iterations per attempt (CVODE's `NLS_MAXCOR`).
const NEWTON_MAXITER: usize = 3;
/// Steps an LU of the iteration matrix is kept at most (CVODE's `MSBP`).
const LU_AGE: usize = 20;
/// Steps a Jacobian is kept at most (CVODE's `MSBJ`).
const JAC_AGE: usize = 50;
/// Relative change of `c = h / alpha_q` that re-factorizes (CVODE's `DGMAX`).
const DC_MAX: f64 = 0.3;
/// Newton's error target relative to the local error test (CVODE's `nlscoef`).
const NEWTON_COEF: f64 = 0.1;
/// Error-estimate bias at orders q and q - 1 (CVODE's `BIAS2`, `BIAS1`) and q + 1 (`BIAS3`).
const BIAS: f64 = 6.0;
const BIAS_UP: f64 = 10.0;
/// A step grows only by at least this (CVODE's `THRESH`), at most by `MAX_FACTOR` (`ETAMX3`).
const THRESH: f64 = 1.5;
const MAX_FACTOR: f64 = 10.0;

/// `gamma_k = sum_{j<=k} 1/j`; the BDF of order k is `sum_{j<=k} D^j y_{n+1} / j = h f`.
fn gamma(k: usize) -> f64 {
    (1..=k).map(|j| 1.0 / j as f64).sum()
}

/// The BDF's error constant at order `k`: the local error is `D^{k+1} y / (k + 1)`.
fn error_const(k: usize) -> f64 {
    1.0 / (k as f64 + 1.0)
}

/// `R(order, factor)` of SciPy's `BDF` (Shampine, Reichelt 1997, section 2.3):
/// the matrix taking the differences at spacing `h` to those at `factor * h`.
fn r_matrix(order: usize, factor: f64) -> DMatrix<f64> {
    let mut m = DMatrix::<f64>::zeros(order + 1, order + 1);
    for j in 0..=order {
        m[(0, j)] = 1.0;
    }
    for i in 1..=order {
        for j in 1..=order {
            m[(i, j)] = (i as f64 - 1.0 - factor * j as f64) / i as f64;
        }
    }
    // Cumulative product down the columns.
    for i in 1..=order {
        for j in 0..=order {
            m[(i, j)] *= m[(i - 1, j)];
        }
    }
    m
}

/// Re-represent the differences `d[..=order]` (spacing `h`) at spacing `factor * h`:
/// the same polynomial through the same points.
fn change_d(d: &mut [Vec<f64>], order: usize, factor: f64) {
    let ru = r_matrix(order, factor) * r_matrix(order, 1.0);
    let n = d[0].len();
    let mut new = vec![vec![0.0; n]; order + 1];
    for (j, row) in new.iter_mut().enumerate() {
        for (i, di) in d.iter().enumerate().take(order + 1) {
            let a = ru[(i, j)];
            for (r, v) in row.iter_mut().zip(di) {
                *r += a * v;
            }
        }
    }
    for (j, row) in new.into_iter().enumerate() {
        d[j] = row;
    }
}

/// The polynomial of differences `d[..=order]` at spacing `h`, newest point `t`, evaluated at `s`.
fn interpolate(t: f64, h: f64, order: usize, d: &[Vec<f64>], s: f64, out: &mut [f64]) {
    out.copy_from_slice(&d[0]);
    let mut p = 1.0;
    for j in 0..order {
        p *= (s - (t - h * j as f64)) / (h * (1.0 + j as f64));
        for (o, v) in out.iter_mut().zip(&d[j + 1]) {
            *o += p * v;
        }
    }
}

/// The solver: its point, history and Newton data. Kept across spans by the wrapper.
#[derive(Clone, Debug)]
pub struct Bdf {
    t: f64,
    /// Start of the last accepted step (the dense output covers `t_old..=t`).
    t_old: f64,
    /// Backward differences (`MAX_ORDER + 3` rows): `d[0] = y_n`, `d[1] ~ h y'`, ...
    d: Vec<Vec<f64>>,
    order: usize,
    h: f64,
    /// Steps at the current order since it or the step was last chosen (CVODE's `qwait`, counted up).
    n_equal: usize,
    tol: Tolerances,
    jac: Option<DMatrix<f64>>,
    /// Whether the Jacobian was evaluated at this step (a Newton failure then cuts the step).
    jac_current: bool,
    jac_age: usize,
    /// The LU of `I - c J` and its `c`, steps since it was made.
    lu: Option<(nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>, f64)>,
    lu_age: usize,
    /// Newton's convergence-rate estimate (CVODE's `crate`).
    rate: f64,
    /// The last accepted step's polynomial: newest point, spacing, order, differences.
    dense: (f64, f64, usize, Vec<Vec<f64>>),
    /// Failed attempts at this step.
    failures: usize,
}

impl Bdf {
    /// Start at `(t, x)` at order 1; the first step by [`super::initial_step`] unless `hint > 0`.
    pub(crate) fn start<O: Ode>(ode: &mut O, s: &Start, stats: &mut Stats) -> Result<Bdf, SolveError<O::Error>> {
        let (f0, h) = restart(ode, s, 1, stats)?;
        let n = s.x.len();
        let mut d = vec![vec![0.0; n]; MAX_ORDER + 3];
        d[0] = s.x.to_vec();
        d[1] = f0.iter().map(|f| h * f).collect();
        let dense = (s.t, h, 1, d[..2].to_vec());
        Ok(Bdf {
            t: s.t,
            t_old: s.t,
            d,
            order: 1,
            h,
            n_equal: 0,
            tol: s.tol.clone(),
            jac: None,
            jac_current: false,
            jac_age: 0,
            lu: None,
            lu_age: 0,
            rate: 1.0,
            dense,
            failures: 0,
        })
    }

    /// Whether this solver can go on from `t` with the tolerances `tol`: `t` is
    /// inside its last step, and the tolerances are the ones it was started with.
    pub(crate) fn continues_at(&self, t: f64, tol: &Tolerances) -> bool {
        self.t_old <= t && t <= self.t && tol.rtol == self.tol.rtol && tol.atol == self.tol.atol && tol.nominals == self.tol.nominals
    }

    /// The jump `||h f - h p'(t)||_wrms` of a right-hand side `f` at the current
    /// point against the slope there of the interpolation polynomial
    /// (`h p'(t) = sum_{j=1..q} D^j / j`, the BDF formula the last step solved),
    /// at the next step `h`, weighted at the current state.
    pub(crate) fn jump_norm(&self, f: &[f64]) -> f64 {
        let n = f.len();
        let mut e: Vec<f64> = f.iter().map(|v| self.h * v).collect();
        for j in 1..=self.order {
            let c = 1.0 / j as f64;
            for (a, d) in e.iter_mut().zip(&self.d[j]) {
                *a -= c * d;
            }
        }
        let mut w = vec![0.0; n];
        self.tol.weights(&self.d[0], &self.d[0], &mut w);
        wrms(&e, &w)
    }

    /// The current order (for tests and the module docs' measurements).
    pub fn order(&self) -> usize {
        self.order
    }

    fn jacobian<O: Ode>(&mut self, ode: &mut O, t: f64, y: &[f64], stats: &mut Stats) -> Result<(), SolveError<O::Error>> {
        let n = y.len();
        let mut j = vec![0.0; n * n];
        stats.jacobians += 1;
        if !ode.jacobian(t, y, &mut j)? {
            // Forward differences, increments sqrt(eps) relative to the state's scale.
            let mut f = vec![0.0; n];
            ode.rhs(t, y, &mut f)?;
            stats.rhs += 1;
            finite(t, &f)?;
            let mut yp = y.to_vec();
            let mut fp = vec![0.0; n];
            for c in 0..n {
                let scale = y[c].abs().max(self.tol.atol * self.tol.nominals.get(c).copied().unwrap_or(1.0) / self.tol.rtol).max(1e-8);
                let d = 1.5e-8 * scale;
                yp[c] = y[c] + d;
                ode.rhs(t, &yp, &mut fp)?;
                stats.rhs += 1;
                finite(t, &fp)?;
                for r in 0..n {
                    j[c * n + r] = (fp[r] - f[r]) / d;
                }
                yp[c] = y[c];
            }
        }
        if let Some(i) = j.iter().position(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite { t, state: i / n });
        }
        self.jac = Some(DMatrix::from_column_slice(n, n, &j));
        self.jac_current = true;
        self.jac_age = 0;
        self.lu = None;
        Ok(())
    }

    /// Change the step to `factor * h` (the history re-represented at the new spacing).
    fn rescale(&mut self, factor: f64) {
        change_d(&mut self.d, self.order, factor);
        // The last correction, D^{q+1} y ~ h^{q+1} y^{(q+1)}, at the new spacing
        // (CVODE's `cquot`), for the order-increase estimate.
        let s = factor.powi(self.order as i32 + 1);
        for v in &mut self.d[self.order + 1] {
            *v *= s;
        }
        self.h *= factor;
    }

    /// A failed attempt: `StepTooSmall` once the step falls below the time resolution.
    fn fail<E>(&mut self, factor: f64, stats: &mut Stats) -> Result<bool, SolveError<E>> {
        stats.rejected += 1;
        self.failures += 1;
        if self.failures >= 3 && self.order > 1 {
            // CVODE after repeated failures: order 1 (the first difference kept).
            self.order = 1;
            self.n_equal = 0;
        }
        self.rescale(factor);
        if self.h < time_resolution(self.t) {
            return Err(SolveError::StepTooSmall { t: self.t, h: self.h });
        }
        Ok(false)
    }
}

impl Stepper for Bdf {
    fn step<O: Ode>(&mut self, ode: &mut O, stop: Option<f64>, stats: &mut Stats) -> Result<bool, SolveError<O::Error>> {
        let n = self.d[0].len();
        let t = self.t;
        let mut t_new = t + self.h;
        if let Some(ts) = stop {
            // Land on the stop point (CVODE's tstop), not a sliver before it.
            let rest = ts - t;
            if self.h >= rest || rest < 1.1 * self.h {
                self.rescale(rest / self.h);
                t_new = ts;
            }
        }
        let h = self.h;
        let q = self.order;
        let mut pred = vec![0.0; n];
        for dj in &self.d[..=q] {
            for (p, v) in pred.iter_mut().zip(dj) {
                *p += v;
            }
        }
        let alpha = gamma(q);
        let mut psi = vec![0.0; n];
        for j in 1..=q {
            let g = gamma(j) / alpha;
            for (p, v) in psi.iter_mut().zip(&self.d[j]) {
                *p += g * v;
            }
        }
        let c = h / alpha;
        let mut w = vec![0.0; n];
        self.tol.weights(&pred, &pred, &mut w);
        if self.jac.is_none() || self.jac_age >= JAC_AGE {
            self.jacobian(ode, t_new, &pred, stats)?;
        }
        let ec = error_const(q);
        // Newton on y = pred + corr: corr = c f(y) - psi, with I - c_lu J.
        let (y, corr) = loop {
            let refactor = match &self.lu {
                None => true,
                Some((_, c_lu)) => (c / c_lu - 1.0).abs() > DC_MAX || self.lu_age >= LU_AGE,
            };
            if refactor {
                let jac = self.jac.as_ref().expect("evaluated above");
                self.lu = Some(((DMatrix::<f64>::identity(n, n) - jac * c).lu(), c));
                self.lu_age = 0;
                self.rate = 1.0;
            }
            let (lu, c_lu) = self.lu.as_ref().expect("factorized above");
            let scale = if *c_lu == c { 1.0 } else { 2.0 / (1.0 + c / c_lu) };
            let mut y = pred.clone();
            let mut corr = vec![0.0; n];
            let mut f = vec![0.0; n];
            let mut prev = 0.0;
            let mut converged = false;
            for it in 0..NEWTON_MAXITER {
                ode.rhs(t_new, &y, &mut f)?;
                stats.rhs += 1;
                if f.iter().any(|v| !v.is_finite()) {
                    break;
                }
                let g = DVector::from_iterator(n, (0..n).map(|i| c * f[i] - psi[i] - corr[i]));
                let Some(dy) = lu.solve(&g) else { break };
                let dn = scale * wrms(dy.as_slice(), &w);
                if !dn.is_finite() {
                    break;
                }
                for i in 0..n {
                    y[i] += scale * dy[i];
                    corr[i] += scale * dy[i];
                }
                if it > 0 {
                    if dn > 2.0 * prev {
                        break;
                    }
                    self.rate = (0.3 * self.rate).max(dn / prev);
                }
                if dn * self.rate.min(1.0) * ec / NEWTON_COEF <= 1.0 || dn == 0.0 {
                    converged = true;
                    break;
                }
                prev = dn;
            }
            if converged {
                break (y, corr);
            }
            if !self.jac_current {
                // An old Jacobian or LU: refresh both and retry the same step.
                self.jacobian(ode, t_new, &pred, stats)?;
                continue;
            }
            // Newton failed with a fresh Jacobian: a quarter of the step (CVODE's ETACF).
            self.lu = None;
            if self.h * 0.25 < time_resolution(t) {
                finite(t_new, &f)?;
            }
            return self.fail(0.25, stats);
        };
        // Local error test.
        self.tol.weights(&y, &y, &mut w);
        let err = ec * wrms(&corr, &w);
        if err.is_nan() || err > 1.0 {
            let factor = if err.is_finite() { (1.0 / ((BIAS * err).powf(1.0 / (q as f64 + 1.0)) + 1e-6)).clamp(0.1, 0.9) } else { 0.25 };
            // Repeated failures: at most a fifth (CVODE's ETAMXF).
            let factor = if self.failures >= 2 { factor.min(0.2) } else { factor };
            if self.h * factor < time_resolution(t) {
                finite(t_new, &y)?;
            }
            return self.fail(factor, stats);
        }
        // Accepted: update the differences (D^{q+1} y_{n+1} = corr; SciPy's `BDF`).
        self.d[q + 2] = (0..n).map(|i| corr[i] - self.d[q + 1][i]).collect();
        self.d[q + 1] = corr;
        for i in (0..=q).rev() {
            let (a, b) = self.d.split_at_mut(i + 1);
            for (u, v) in a[i].iter_mut().zip(&b[0]) {
                *u += v;
            }
        }
        self.t_old = t;
        self.t = t_new;
        self.n_equal += 1;
        // After a failed attempt the step is kept for at least one step (CVODE's etamax = 1).
        let after_failure = self.failures > 0;
        self.failures = 0;
        self.jac_current = false;
        self.jac_age += 1;
        self.lu_age += 1;
        stats.steps += 1;
        self.dense = (t_new, h, q, self.d[..=q].to_vec());
        if self.n_equal < q + 1 || after_failure {
            return Ok(true);
        }
        // Order and step for the next steps: the largest step of q - 1, q, q + 1.
        let eta = |e: f64, bias: f64, p: usize| 1.0 / ((bias * e).powf(1.0 / p as f64) + 1e-6);
        let mut best = (q, eta(err, BIAS, q + 1));
        if q > 1 {
            let e = error_const(q - 1) * wrms(&self.d[q], &w);
            let v = eta(e, BIAS, q);
            if v > best.1 {
                best = (q - 1, v);
            }
        }
        if q < MAX_ORDER {
            let e = error_const(q + 1) * wrms(&self.d[q + 2], &w);
            let v = eta(e, BIAS_UP, q + 2);
            if v > best.1 {
                best = (q + 1, v);
            }
        }
        let (new_q, factor) = best;
        if factor < THRESH && new_q == q {
            // Keep step and order (CVODE's THRESH): no rescaling.
            self.n_equal = 0;
            return Ok(true);
        }
        self.order = new_q;
        self.n_equal = 0;
        self.rescale(factor.min(MAX_FACTOR));
        Ok(true)
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn t_old(&self) -> f64 {
        self.t_old
    }

    fn x(&self) -> &[f64] {
        &self.d[0]
    }

    fn dense(&self, s: f64, out: &mut [f64]) {
        if s == self.t {
            out.copy_from_slice(&self.d[0]);
            return;
        }
        let (t, h, q, d) = &self.dense;
        interpolate(*t, *h, *q, d, s, out);
    }

    fn h(&self) -> f64 {
        self.h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn change_d_keeps_the_interpolation_polynomial() {
        // p(s) = 1 + 2 s - s^2 + 0.5 s^3 through points at spacing 0.1 ending at t = 1;
        // its backward differences there, rescaled to spacing 0.037, give the same p.
        let p = |s: f64| 1.0 + 2.0 * s - s * s + 0.5 * s * s * s;
        let (t, h, q) = (1.0, 0.1, 3);
        let vals: Vec<f64> = (0..=q).map(|j| p(t - h * j as f64)).collect();
        // Backward differences: D^0 = p(t), D^j = D^{j-1}(t) - D^{j-1}(t - h).
        let mut d = vec![vec![0.0]; MAX_ORDER + 3];
        let mut row = vals.clone();
        for dj in d.iter_mut().take(q + 1) {
            *dj = vec![row[0]];
            row = row.windows(2).map(|w| w[0] - w[1]).collect();
        }
        let mut out = [0.0];
        for s in [0.95, 0.9, 0.8, 1.05] {
            interpolate(t, h, q, &d, s, &mut out);
            assert!((out[0] - p(s)).abs() < 1e-12, "s = {s}: {} vs {}", out[0], p(s));
        }
        change_d(&mut d, q, 0.37);
        for s in [0.95, 0.9, 0.8, 1.05] {
            interpolate(t, 0.037, q, &d, s, &mut out);
            assert!((out[0] - p(s)).abs() < 1e-12, "rescaled, s = {s}: {} vs {}", out[0], p(s));
        }
    }

    #[test]
    fn the_finite_difference_jacobian_is_the_analytic_one_to_its_truncation_error() {
        // Stiff VanDerPol (mu = 1000) at y = (1.5, -0.3), where by hand
        // J = [[0, 1], [-2 mu y0 y1 - 1, mu (1 - y0^2)]] = [[0, 1], [899, -1250]].
        // Forward differences with increments 1.5e-8 max(|y_i|, atol / rtol, 1e-8):
        // column 0 errs by f1's curvature, mu |y1| d = 6.75e-6 (7.5e-9 of 899),
        // column 1 (f linear in y1) by rounding only. One Jacobian, n + 1 right-hand sides.
        use super::super::test_models::{NoJacobian, VanDerPol};
        let tol = Tolerances { rtol: 1e-6, atol: 1e-9, nominals: vec![1.0, 1.0] };
        let y = [1.5, -0.3];
        let mut ode = NoJacobian(VanDerPol { mu: 1000.0, rhs_calls: 0 });
        let mut st = Stats::default();
        let start = Start { t: 0.0, x: &y, tol: &tol, hint: 1e-3, span: 1.0, f0: None };
        let mut b = Bdf::start(&mut ode, &start, &mut st).unwrap();
        let before = (st.rhs, ode.0.rhs_calls);
        b.jacobian(&mut ode, 0.0, &y, &mut st).unwrap();
        assert_eq!((st.jacobians, st.rhs - before.0, ode.0.rhs_calls - before.1), (1, 3, 3));
        let j = b.jac.as_ref().unwrap();
        let exact = [[0.0, 1.0], [899.0, -1250.0]];
        for (r, row) in exact.iter().enumerate() {
            for (c, e) in row.iter().enumerate() {
                let err = (j[(r, c)] - e).abs();
                // Measured: 9.6e-6 and 6.3e-6 in the second row (curvature and rounding,
                // eps |f1| / d = 1.8e-5 at most), 3.6e-9 and 0 in the first.
                assert!(err < 2e-5, "J[{r}][{c}] = {} by differences, {e} by hand", j[(r, c)]);
            }
        }
    }

    /// Step `b` on `ode` until `t_end` (no stop point), recording each attempt as
    /// (accepted, t before, h tried, order tried, h next, order next).
    fn attempts<O: Ode>(b: &mut Bdf, ode: &mut O, t_end: f64, st: &mut Stats) -> Vec<(bool, f64, f64, usize, f64, usize)> {
        let mut out = Vec::new();
        while b.t < t_end {
            let (t, h, q) = (b.t, b.h, b.order);
            let ok = b.step(ode, None, st).map_err(|_| "solver error").unwrap();
            out.push((ok, t, h, q, b.h, b.order));
            assert!(out.len() < 100_000, "no end");
        }
        out
    }

    #[test]
    fn every_accepted_step_solves_the_bdf_formula_and_interpolates_the_points_before() {
        // The definition of the method (Hairer-Wanner II, III.1): the new point solves
        // sum_{j=1..q} D^j y_{n+1} / j = h f(t_{n+1}, y_{n+1}) to Newton's tolerance
        // (CVODE's test: the estimated iteration error times the error constant below
        // NEWTON_COEF = 0.1 of the local error test; the estimate uses the convergence
        // rate, so the true error may exceed it a little), and the differences represent
        // the polynomial through the last q + 1 points, so it passes through the previous
        // one (D^1 y_{n+1} = y_{n+1} - y_n).
        use super::super::test_models::VanDerPol;
        let tol = Tolerances { rtol: 1e-6, atol: 1e-9, nominals: vec![1.0, 1.0] };
        let mut ode = VanDerPol { mu: 10.0, rhs_calls: 0 };
        let mut st = Stats::default();
        let y0 = [2.0, 0.0];
        let mut b = Bdf::start(&mut ode, &Start { t: 0.0, x: &y0, tol: &tol, hint: 0.0, span: 20.0, f0: None }, &mut st).unwrap();
        let (mut worst_residual, mut worst_prev, mut orders) = (0.0_f64, 0.0_f64, [0usize; MAX_ORDER + 1]);
        while b.t < 20.0 {
            let before = b.d[0].clone();
            if !b.step(&mut ode, None, &mut st).unwrap() {
                continue;
            }
            // The formula of the step just taken: its point, spacing, order and
            // differences are the dense output's.
            let (t, h, q, d) = (b.dense.0, b.dense.1, b.dense.2, &b.dense.3);
            let mut f = [0.0; 2];
            ode.rhs(t, &d[0], &mut f).unwrap();
            // Newton's remaining error: the residual g = c f(y) - psi - corr (the BDF
            // formula over gamma_q) through the exact iteration matrix, delta = (I - c J)^-1 g.
            let c = h / gamma(q);
            let mut g = DVector::zeros(2);
            for i in 0..2 {
                g[i] = c * f[i] - (1..=q).map(|j| d[j][i] / j as f64).sum::<f64>() / gamma(q);
            }
            let mut jac = [0.0; 4];
            ode.jacobian(t, &d[0], &mut jac).unwrap();
            let m = DMatrix::<f64>::identity(2, 2) - DMatrix::from_column_slice(2, 2, &jac) * c;
            let delta = m.lu().solve(&g).unwrap();
            let mut w = [0.0; 2];
            tol.weights(&d[0], &d[0], &mut w);
            // Times the error constant: what Newton's test holds below NEWTON_COEF.
            worst_residual = worst_residual.max(error_const(q) * wrms(delta.as_slice(), &w));
            let mut at_prev = [0.0; 2];
            interpolate(t, h, q, d, t - h, &mut at_prev);
            worst_prev = worst_prev.max(wrms(&[at_prev[0] - before[0], at_prev[1] - before[1]], &w));
            orders[q] += 1;
        }
        // Measured: Newton's error times the error constant 0.154 at most; the previous
        // point reproduced to 5.0e-7 of the tolerance (rounding: 1e-15 absolute on the
        // state near zero, whose weight is 1 / atol); orders 1..5 all used (2, 9, 12,
        // 92, 600 steps).
        assert!(worst_residual < 0.3, "Newton's error {worst_residual} of the tolerance");
        assert!(worst_prev < 2e-6, "previous point off by {worst_prev}");
        assert!(orders[1..].iter().filter(|&&n| n > 0).count() >= 4, "orders used {orders:?}");
    }

    #[test]
    fn the_order_rises_to_five_on_a_smooth_problem_at_a_tight_tolerance() {
        // Variable-order BDF picks the highest order a smooth solution allows at a tight
        // tolerance (Shampine-Reichelt 1997, sec. 2.3; CVODE's qmax = 5): on x' = -x at
        // rtol 1e-10 every order from 1 to 5 is taken in turn, each for at least q + 1
        // steps before the next change (CVODE's qwait), and x(10) = exp(-10) to within
        // a few rtol.
        use super::super::test_models::Decay;
        let tol = Tolerances { rtol: 1e-10, atol: 1e-14, nominals: vec![1.0] };
        let mut ode = Decay { k: 1.0, level: 0.0, rhs_calls: 0 };
        let mut st = Stats::default();
        let mut b = Bdf::start(&mut ode, &Start { t: 0.0, x: &[1.0], tol: &tol, hint: 0.0, span: 10.0, f0: None }, &mut st).unwrap();
        let log = attempts(&mut b, &mut ode, 10.0, &mut st);
        let accepted: Vec<_> = log.iter().filter(|a| a.0).collect();
        let mut first_at = [usize::MAX; MAX_ORDER + 1];
        let mut run = (accepted[0].3, 0usize);
        for (k, a) in accepted.iter().enumerate() {
            first_at[a.3] = first_at[a.3].min(k);
            if a.3 == run.0 {
                run.1 += 1;
            } else {
                // An order change comes only after q + 1 steps at the old order.
                assert!(run.1 >= run.0 + 1, "order {} left after {} steps", run.0, run.1);
                assert_eq!((a.3 as i64 - run.0 as i64).abs(), 1, "order jumps from {} to {}", run.0, a.3);
                run = (a.3, 1);
            }
        }
        assert!(first_at.iter().skip(1).all(|&k| k < usize::MAX), "orders reached {first_at:?}");
        assert!(first_at[1] < first_at[2] && first_at[2] < first_at[3] && first_at[3] < first_at[4] && first_at[4] < first_at[5]);
        // Measured: 68.5 rtol off exp(-t) relative at the last point (the global error
        // of BDF on Dahlquist's equation, as in tests/model_exchange.rs).
        let rel = (b.d[0][0] / (-b.t).exp() - 1.0).abs() / tol.rtol;
        assert!(rel < 200.0, "x({}) off by {rel} rtol", b.t);
    }

    #[test]
    fn the_step_lands_on_a_stop_point_within_a_tenth_of_a_step_and_the_next_step_is_h() {
        // CVODE's tstop: a step ending within 10 % beyond the stop point is stretched or
        // shortened onto it, never leaving a sliver; a stop point further away is not
        // touched. Between, the step taken is the solver's `h`.
        use super::super::test_models::Decay;
        let tol = Tolerances { rtol: 1e-6, atol: 1e-10, nominals: vec![1.0] };
        for (beyond, lands) in [(1.05, true), (0.95, true), (1.2, false)] {
            let mut ode = Decay { k: 1.0, level: 0.0, rhs_calls: 0 };
            let mut st = Stats::default();
            let mut b = Bdf::start(&mut ode, &Start { t: 0.0, x: &[1.0], tol: &tol, hint: 1e-3, span: 1.0, f0: None }, &mut st).unwrap();
            let h = b.h();
            assert_eq!(h, 1e-3);
            let stop = beyond * h;
            assert!(b.step(&mut ode, Some(stop), &mut st).unwrap());
            if lands {
                assert_eq!(b.t(), stop, "stop at {beyond} h");
            } else {
                assert_eq!(b.t(), h, "stop at {beyond} h");
            }
            // And the state is the closed form there (order 1, one step: x = 1 / (1 + h), to O(h^2)).
            let exact = 1.0 / (1.0 + b.t());
            assert!((b.x()[0] - exact).abs() < 1e-9, "{} vs implicit Euler's {exact}", b.x()[0]);
        }
    }

    #[test]
    fn a_kink_cuts_the_step_by_cvodes_factors_and_three_failures_drop_the_order_to_one() {
        // CVODE's rules after a failed error test (user guide, "Mathematical
        // considerations"; cvode.c's cvHandleNFlag and cvSetEta): the step shrinks by
        // 0.1 to 0.9; from the third failure of one step at most to a fifth
        // (ETAMXF = 0.2), and the order is dropped to 1; after the step is passed the
        // step is kept for one step (etamax = 1).
        // A kink after a smooth lead-in that raises the order: x' = cos 3t, plus 2 from
        // t = 1 on; the step across it fails at order 5, 4, then 3 and drops to 1.
        struct Kink;
        impl Ode for Kink {
            type Error = ();
            fn rhs(&mut self, t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
                dx[0] = (3.0 * t).cos() + if t < 1.0 { 0.0 } else { 2.0 };
                Ok(())
            }
            fn jacobian(&mut self, _t: f64, _x: &[f64], j: &mut [f64]) -> Result<bool, ()> {
                j[0] = 0.0;
                Ok(true)
            }
        }
        let tol = Tolerances { rtol: 1e-8, atol: 1e-8, nominals: vec![1.0] };
        let mut st = Stats::default();
        let mut b = Bdf::start(&mut Kink, &Start { t: 0.0, x: &[0.0], tol: &tol, hint: 1e-4, span: 2.0, f0: None }, &mut st).unwrap();
        let log = attempts(&mut b, &mut Kink, 2.0, &mut st);
        let mut failures = 0;
        let mut saw_third = false;
        for (k, &(ok, _, h, q, h_next, q_next)) in log.iter().enumerate() {
            if ok {
                if failures > 0 {
                    // The step after a failure is kept: no change of step or order.
                    assert_eq!((h_next, q_next), (h, q), "attempt {k}: changed right after a failure");
                }
                failures = 0;
                continue;
            }
            failures += 1;
            let factor = h_next / h;
            assert!((0.1 - 1e-12..=0.9 + 1e-12).contains(&factor), "attempt {k}: factor {factor}");
            if failures >= 3 {
                saw_third = true;
                assert!(factor <= 0.2 + 1e-12, "attempt {k}, failure {failures}: factor {factor}");
                assert_eq!(q_next, 1, "attempt {k}: order {q_next} after {failures} failures");
            } else if q > 1 {
                assert_eq!(q_next, q, "attempt {k}: order changed after {failures} failure(s)");
            }
        }
        assert!(saw_third, "the kink never failed three times: {:?}", log.iter().filter(|a| !a.0).collect::<Vec<_>>());
        // Every failed attempt counted, every accepted one a step.
        let failed = log.iter().filter(|a| !a.0).count() as u64;
        assert_eq!((st.rejected, st.steps), (failed, log.len() as u64 - failed));
        // x = sin(3 t) / 3 + 2 (t - 1) after the kink by the closed form; the solver goes
        // through it to the tolerance. Measured: 5.2e-8.
        let exact = (3.0 * b.t).sin() / 3.0 + 2.0 * (b.t - 1.0);
        assert!((b.d[0][0] - exact).abs() < 1.5e-7, "x({}) = {} against {exact}", b.t, b.d[0][0]);
    }

    #[test]
    fn a_right_hand_side_that_turns_nan_is_named_and_one_no_step_passes_is_step_too_small() {
        // Newton meets NaN at every attempt after the start: each failure quarters the step
        // (CVODE's ETACF = 0.25) until the next would be below the time resolution at t = 0
        // (1e-13): from 1e-3, 1e-3 / 4^k < 1e-13 first at k = 17 (log 1e10 / log 4 = 16.6),
        // so 16 failures shrink it and the 17th names the non-finite derivative.
        use super::super::test_models::{NanAfterStart, Relay};
        let tol = Tolerances { rtol: 1e-6, atol: 1e-9, nominals: vec![1.0] };
        let mut st = Stats::default();
        let mut b = Bdf::start(&mut NanAfterStart, &Start { t: 0.0, x: &[1.0], tol: &tol, hint: 1e-3, span: 1.0, f0: None }, &mut st).unwrap();
        let err = loop {
            match b.step(&mut NanAfterStart, None, &mut st) {
                Ok(ok) => assert!(!ok, "a NaN step accepted"),
                Err(e) => break e,
            }
        };
        assert!(matches!(err, SolveError::NonFinite { state: 0, t } if t > 0.0), "not NonFinite");
        assert_eq!(st.rejected, 16);
        // A finite right-hand side no step passes: x' = -1e12 above 1, 1e12 below (a relay
        // held at 1): the error test fails down to the resolution, then StepTooSmall.
        let mut st = Stats::default();
        let mut b = Bdf::start(&mut Relay, &Start { t: 0.0, x: &[1.0], tol: &tol, hint: 1e-3, span: 1.0, f0: None }, &mut st).unwrap();
        let err = loop {
            match b.step(&mut Relay, None, &mut st) {
                Ok(_) => assert!(st.steps < 10_000, "no end"),
                Err(e) => break e,
            }
        };
        assert!(matches!(err, SolveError::StepTooSmall { h, .. } if h < 1e-13), "not StepTooSmall");
    }

    #[test]
    fn rescaling_scales_the_last_correction_as_h_to_the_order_plus_one() {
        // D^{q+1} y ~ h^{q+1} y^{(q+1)} (CVODE's cquot): rescaling the step by r multiplies
        // the stored last correction by r^(q+1), and the step by r.
        use super::super::test_models::Decay;
        let tol = Tolerances { rtol: 1e-6, atol: 1e-10, nominals: vec![1.0] };
        let mut ode = Decay { k: 1.0, level: 0.0, rhs_calls: 0 };
        let mut st = Stats::default();
        let mut b = Bdf::start(&mut ode, &Start { t: 0.0, x: &[1.0], tol: &tol, hint: 1e-3, span: 1.0, f0: None }, &mut st).unwrap();
        b.order = 3;
        b.d[4] = vec![2.0];
        b.rescale(0.5);
        assert_eq!(b.d[4], vec![2.0 * 0.5_f64.powi(4)]);
        assert_eq!(b.h, 0.5e-3);
    }

    #[test]
    fn gamma_gives_the_textbook_bdf2() {
        // BDF2 (Hairer-Wanner II, III.1): 3/2 y_{n+1} - 2 y_n + 1/2 y_{n-1} = h f, i.e.
        // D y + D^2 y / 2 = h f: gamma_2 = 3/2, error constant 1/3.
        assert_eq!(gamma(2), 1.5);
        assert_eq!(error_const(2), 1.0 / 3.0);
    }
}
