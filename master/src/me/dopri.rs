//! Dormand-Prince 5(4) (`solver = "rk45"`): the explicit Runge-Kutta pair of
//! Dormand and Prince (1980) with local extrapolation (the 5th-order solution is
//! kept), first-same-as-last, step control by the 4th-order embedded error, and
//! the 4th-order continuous extension of Hairer, Norsett, Wanner, *Solving
//! Ordinary Differential Equations I*, 2nd ed., section II.6 (coefficients as in
//! their code DOPRI5), used to locate events inside a step.
//!
//! Architecture invariant: pure; every model call goes through [`Ode`].

use super::{finite, restart, time_resolution, Start, wrms, Ode, SolveError, Stats, Stepper, Tolerances};

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// 5th-order minus 4th-order weights.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Dense-output weights (DOPRI5's `d`).
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// The solver over one span.
pub(crate) struct Dopri {
    t: f64,
    x: Vec<f64>,
    /// `f(t, x)` (first same as last).
    f: Vec<f64>,
    h: f64,
    tol: Tolerances,
    k: [Vec<f64>; 7],
    y: Vec<f64>,
    w: Vec<f64>,
    /// The last accepted step's start and size, and its dense-output coefficients.
    told: f64,
    hold: f64,
    rcont: [Vec<f64>; 5],
    rejected_last: bool,
}

impl Dopri {
    /// Start at `(t, x)`, with the step `hint` when positive.
    pub(crate) fn start<O: Ode>(ode: &mut O, s: &Start, stats: &mut Stats) -> Result<Dopri, SolveError<O::Error>> {
        let (t, x, tol) = (s.t, s.x, s.tol);
        let n = x.len();
        let (f, h) = restart(ode, s, 5, stats)?;
        let z = || vec![0.0; n];
        Ok(Dopri {
            t,
            x: x.to_vec(),
            f,
            h,
            tol: tol.clone(),
            k: [z(), z(), z(), z(), z(), z(), z()],
            y: z(),
            w: z(),
            told: t,
            hold: 0.0,
            rcont: [x.to_vec(), z(), z(), z(), z()],
            rejected_last: false,
        })
    }
}

impl Stepper for Dopri {
    fn step<O: Ode>(&mut self, ode: &mut O, stop: Option<f64>, stats: &mut Stats) -> Result<bool, SolveError<O::Error>> {
        let n = self.x.len();
        let t_end = stop.unwrap_or(f64::INFINITY);
        let rest = t_end - self.t;
        let mut h = self.h.min(rest);
        if rest - h < 0.01 * h {
            h = rest;
        }
        self.k[0].copy_from_slice(&self.f);
        let mut bad = false;
        for s in 1..7 {
            for i in 0..n {
                let mut acc = 0.0;
                for j in 0..s {
                    acc += A[s][j] * self.k[j][i];
                }
                self.y[i] = self.x[i] + h * acc;
            }
            let (head, tail) = self.k.split_at_mut(s);
            let _ = head;
            ode.rhs(self.t + C[s] * h, &self.y, &mut tail[0])?;
            stats.rhs += 1;
            if tail[0].iter().any(|v| !v.is_finite()) {
                bad = true;
                break;
            }
        }
        // After stage 7, `y` is the 5th-order solution at t + h (A[6] are its weights).
        let err = if bad {
            f64::INFINITY
        } else {
            self.tol.weights(&self.x, &self.y, &mut self.w);
            let mut e = vec![0.0; n];
            for (i, ei) in e.iter_mut().enumerate() {
                *ei = h * (0..7).map(|s| E[s] * self.k[s][i]).sum::<f64>();
            }
            wrms(&e, &self.w)
        };
        // NaN too: a non-finite estimate rejects the step.
        if err.is_nan() || err > 1.0 {
            stats.rejected += 1;
            let fac = if err.is_finite() { (0.9 * err.powf(-0.2)).clamp(0.2, 1.0) } else { 0.25 };
            self.h = h * fac;
            self.rejected_last = true;
            if self.h < time_resolution(self.t) {
                if bad {
                    let mut f = vec![0.0; n];
                    ode.rhs(self.t + h, &self.y, &mut f)?;
                    stats.rhs += 1;
                    finite(self.t + h, &f)?;
                    finite(self.t + h, &self.y)?;
                }
                return Err(SolveError::StepTooSmall { t: self.t, h: self.h });
            }
            return Ok(false);
        }
        // Accepted: the dense-output coefficients of this step.
        for i in 0..n {
            let dy = self.y[i] - self.x[i];
            let bspl = h * self.k[0][i] - dy;
            self.rcont[0][i] = self.x[i];
            self.rcont[1][i] = dy;
            self.rcont[2][i] = bspl;
            self.rcont[3][i] = dy - h * self.k[6][i] - bspl;
            self.rcont[4][i] = h * (0..7).map(|s| D[s] * self.k[s][i]).sum::<f64>();
        }
        self.told = self.t;
        self.hold = h;
        self.t = if h == rest { t_end } else { self.t + h };
        self.x.copy_from_slice(&self.y);
        self.f.copy_from_slice(&self.k[6]);
        stats.steps += 1;
        let max = if self.rejected_last { 1.0 } else { 5.0 };
        let fac = if err == 0.0 { max } else { (0.9 * err.powf(-0.2)).clamp(0.2, max) };
        self.rejected_last = false;
        // Keep the controller's step, not the one cut short by the span's end.
        self.h = if h == rest && self.h > h { self.h } else { h * fac };
        Ok(true)
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn t_old(&self) -> f64 {
        self.told
    }

    fn x(&self) -> &[f64] {
        &self.x
    }

    fn dense(&self, t: f64, out: &mut [f64]) {
        if self.hold == 0.0 || t == self.t {
            out.copy_from_slice(&self.x);
            return;
        }
        let th = (t - self.told) / self.hold;
        let th1 = 1.0 - th;
        let r = &self.rcont;
        for i in 0..out.len() {
            out[i] = r[0][i] + th * (r[1][i] + th1 * (r[2][i] + th * (r[3][i] + th1 * r[4][i])));
        }
    }

    fn h(&self) -> f64 {
        self.h
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_models::Decay;
    use super::*;

    fn solver<O: Ode>(ode: &mut O, x0: &[f64], hint: f64, tol: &Tolerances, st: &mut Stats) -> Dopri {
        Dopri::start(ode, &Start { t: 0.0, x: x0, tol, hint, span: 1e9, f0: None }, st).map_err(|_| "start").unwrap()
    }

    fn tol1(rtol: f64, atol: f64) -> Tolerances {
        Tolerances { rtol, atol, nominals: vec![1.0] }
    }

    #[test]
    fn a_zero_error_step_grows_fivefold_and_a_step_after_a_rejection_does_not_grow() {
        // The controller of Hairer-Norsett-Wanner I, II.4 (eq. 4.13) as DOPRI5 has it:
        // h_new = h min(facmax, max(facmin, 0.9 err^(-1/5))), facmax = 5 (1 right after a
        // rejection), facmin = 0.2. On x' = 0 every stage is 0, the estimate exactly 0:
        // the step grows by 5 each time.
        use super::super::test_models::Scalar;
        let mut ode = Scalar(|_| 0.0);
        let mut st = Stats::default();
        let tol = tol1(1e-6, 1e-9);
        let mut s = solver(&mut ode, &[1.0], 1e-3, &tol, &mut st);
        for k in 1..=3 {
            assert!(s.step(&mut ode, None, &mut st).unwrap());
            assert!((s.h() / (1e-3 * 5f64.powi(k)) - 1.0).abs() < 1e-12, "step {k}: h = {}", s.h());
        }
        // x' = -100 x from a step of 0.5: rejected (its error is far above 1), the next
        // tried between a fifth and all of it; accepted steps never grow more than 5x,
        // and not at all right after a rejection.
        let mut ode = Decay { k: 100.0, level: 0.0, rhs_calls: 0 };
        let mut s = solver(&mut ode, &[1.0], 0.5, &tol, &mut st);
        let mut rejected_last = false;
        let mut rejections = 0;
        while s.t() < 0.05 {
            let h = s.h();
            let ok = s.step(&mut ode, None, &mut st).unwrap();
            let r = s.h() / h;
            if ok {
                assert!(r <= if rejected_last { 1.0 } else { 5.0 } && r >= 0.2, "accepted: factor {r} (after a rejection: {rejected_last})");
            } else {
                rejections += 1;
                assert!((0.2..1.0).contains(&r), "rejected: factor {r}");
            }
            rejected_last = !ok;
        }
        assert!(rejections >= 2, "{rejections} rejections");
        // And the result is the closed form to the tolerance (measured 1.4e-6 relative at rtol 1e-6).
        let rel = (s.x()[0] / (-100.0 * s.t()).exp() - 1.0).abs();
        assert!(rel < 5e-6, "x({}) off by {rel}", s.t());
    }

    #[test]
    fn every_attempt_costs_six_right_hand_sides_and_each_is_counted() {
        // Dormand-Prince has 7 stages and is first-same-as-last: the start evaluates f once,
        // every attempt (accepted or rejected) 6 more. On x' = -100 x from a step of 0.5
        // (some attempts rejected), the model's own count and the solver's agree with that.
        let tol = tol1(1e-6, 1e-9);
        let mut ode = Decay { k: 100.0, level: 0.0, rhs_calls: 0 };
        let mut st = Stats::default();
        let mut s = solver(&mut ode, &[1.0], 0.5, &tol, &mut st);
        let mut attempts = 0;
        while s.t() < 0.05 {
            s.step(&mut ode, None, &mut st).unwrap();
            attempts += 1;
        }
        assert!(st.rejected > 0 && st.steps > 0);
        assert_eq!(st.steps + st.rejected, attempts);
        assert_eq!((st.rhs, ode.rhs_calls), (1 + 6 * attempts, 1 + 6 * attempts));
    }

    #[test]
    fn a_step_within_a_hundredth_of_the_stop_lands_on_it_and_the_controllers_step_is_kept() {
        // No sliver at the end of a span: a step that would stop within 1 % of a step short
        // of `stop` is stretched onto it; a step cut short by the span's end leaves the
        // controller's own step for the next span (the span end is no error estimate).
        use super::super::test_models::Scalar;
        let tol = tol1(1e-6, 1e-9);
        let mut st = Stats::default();
        // From t = 1 (the rest to the stop is measured from the current time).
        for (stop, lands) in [(1.01005, true), (1.0102, false)] {
            let mut ode = Scalar(|_| 0.0);
            let mut s = Dopri::start(&mut ode, &Start { t: 1.0, x: &[1.0], tol: &tol, hint: 1e-2, span: 1.0, f0: None }, &mut st).map_err(|_| "start").unwrap();
            assert!(s.step(&mut ode, Some(stop), &mut st).unwrap());
            assert_eq!(s.t(), if lands { stop } else { 1.01 }, "stop {stop}");
        }
        let mut ode = Scalar(|_| 0.0);
        let mut s = solver(&mut ode, &[1.0], 1.0, &tol, &mut st);
        assert!(s.step(&mut ode, Some(0.1), &mut st).unwrap());
        assert_eq!((s.t(), s.h()), (0.1, 1.0));
    }

    #[test]
    fn a_right_hand_side_that_turns_nan_is_named_after_the_step_falls_below_the_resolution() {
        // Every attempt meets a NaN stage, is rejected, and quarters the step: from 1e-3
        // the step falls below the time resolution at t = 0 (1e-13) at the 17th rejection
        // (1e-3 / 4^k < 1e-13 first for k = 17, log 1e10 / log 4 = 16.6); then the
        // failure is the non-finite right-hand side, named at the last attempt's end.
        use super::super::test_models::{NanAfterStart, Relay};
        let tol = tol1(1e-6, 1e-9);
        let mut st = Stats::default();
        let mut s = solver(&mut NanAfterStart, &[1.0], 1e-3, &tol, &mut st);
        let err = loop {
            match s.step(&mut NanAfterStart, None, &mut st) {
                Ok(ok) => assert!(!ok, "a NaN step accepted"),
                Err(e) => break e,
            }
        };
        assert_eq!(st.rejected, 17);
        let last = 1e-3 * 0.25f64.powi(16);
        match err {
            SolveError::NonFinite { t, state } => assert_eq!((t, state), (last, 0)),
            _ => panic!("not NonFinite"),
        }
        // A finite right-hand side that no step passes ends as StepTooSmall: the relay.
        let mut st = Stats::default();
        let mut ode = Relay;
        let mut s = solver(&mut ode, &[1.0], 1e-3, &tol, &mut st);
        let err = loop {
            match s.step(&mut ode, None, &mut st) {
                Ok(ok) => assert!(!ok, "a step of a blow-up accepted"),
                Err(e) => break e,
            }
        };
        assert!(matches!(err, SolveError::StepTooSmall { t, h } if t == 0.0 && h < 1e-13), "not StepTooSmall");
    }

    #[test]
    fn the_dense_output_is_c1_with_the_step_at_both_ends() {
        // HNW I, II.6: DOPRI5's continuous extension takes the values and the slopes
        // f(t_old, x_old), f(t, x) of the step at its ends. On x' = -x, one step of 0.3.
        let tol = tol1(1.0, 1e9);
        let mut ode = Decay { k: 1.0, level: 0.0, rhs_calls: 0 };
        let mut st = Stats::default();
        let mut s = solver(&mut ode, &[1.0], 0.3, &tol, &mut st);
        assert!(s.step(&mut ode, Some(0.3), &mut st).unwrap());
        let x1 = s.x()[0];
        let at = |s: &Dopri, t: f64| {
            let mut o = [0.0];
            s.dense(t, &mut o);
            o[0]
        };
        assert_eq!(at(&s, 0.0), 1.0);
        assert!((at(&s, 0.3 - 1e-15) - x1).abs() < 1e-14);
        let d = 1e-6;
        let slope0 = (at(&s, d) - at(&s, 0.0)) / d;
        let slope1 = (at(&s, 0.3) - at(&s, 0.3 - d)) / d;
        // Measured: 5.0e-7 and 3.7e-7, the difference quotients' own truncation |x''| d / 2
        // (5e-7 and 3.7e-7): the extension's slopes are f at both ends.
        assert!((slope0 - -1.0).abs() < 1e-6, "slope at the start {slope0}");
        assert!((slope1 - -x1).abs() < 1e-6, "slope at the end {slope1} vs {}", -x1);
        // Inside, the 4th-order extension: measured 9.8e-7 off exp(-t) at t = 0.15.
        assert!((at(&s, 0.15) - (-0.15f64).exp()).abs() < 3e-6, "{}", at(&s, 0.15));
    }

    /// `x' = (k + 1) t^k` (a quadrature, `x` not involved) or, with `coupled`, `x' = -2 t x`
    /// (`x = x0 exp(t0^2 - t^2)`): time and state together, which only the stages' nodes
    /// `c` couple.
    struct InTime {
        k: i32,
        coupled: bool,
    }
    impl Ode for InTime {
        type Error = ();
        fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
            dx[0] = if self.coupled { -2.0 * t * x[0] } else { f64::from(self.k + 1) * t.powi(self.k) };
            Ok(())
        }
    }

    #[test]
    fn a_polynomial_in_time_of_degree_four_is_integrated_exactly() {
        // Order conditions (HNW I, II.1): a method of order 5 integrates x' = p(t) exactly
        // for p of degree <= 4 (its nodes c and weights b satisfy sum b_i c_i^k = 1/(k+1),
        // k <= 4), and the 4th-order continuous extension does so for degree <= 3 inside
        // the step. x' = 5 t^4 from 0 over one step of 1: x(1) = 1; x' = 4 t^3: x(t) = t^4.
        let tol = tol1(1.0, 1e9);
        let mut st = Stats::default();
        let mut ode = InTime { k: 4, coupled: false };
        let mut s = solver(&mut ode, &[0.0], 1.0, &tol, &mut st);
        assert!(s.step(&mut ode, Some(1.0), &mut st).unwrap());
        assert!((s.x()[0] - 1.0).abs() < 1e-14, "x(1) = {}", s.x()[0]);
        let mut ode = InTime { k: 3, coupled: false };
        let mut s = solver(&mut ode, &[0.0], 1.0, &tol, &mut st);
        assert!(s.step(&mut ode, Some(1.0), &mut st).unwrap());
        for t in [0.25, 0.5, 0.9] {
            let mut o = [0.0];
            s.dense(t, &mut o);
            assert!((o[0] - t.powi(4)).abs() < 1e-14, "x({t}) = {} by the dense output", o[0]);
        }
    }

    #[test]
    fn the_step_is_fifth_order_where_time_and_state_are_coupled() {
        // The order conditions that involve the nodes c and the stage values together
        // (sum b_i c_i a_ij ...) show only on a non-autonomous equation in x: x' = -2 t x
        // from x(0.5) = 1, x(0.5 + h) = exp(0.25 - (0.5 + h)^2). The local error of one
        // step is O(h^6): halving h divides it by ~64 (measured log2 ratio: see below).
        let err = |h: f64| {
            let tol = tol1(1.0, 1e9);
            let mut st = Stats::default();
            let mut ode = InTime { k: 0, coupled: true };
            let mut s = Dopri::start(&mut ode, &Start { t: 0.5, x: &[1.0], tol: &tol, hint: h, span: h, f0: None }, &mut st).map_err(|_| "start").unwrap();
            assert!(s.step(&mut ode, Some(0.5 + h), &mut st).unwrap());
            (s.x()[0] - (0.25 - (0.5 + h) * (0.5 + h)).exp()).abs()
        };
        // Measured: log2 ratios 6.86, 6.53, 6.31, 6.22 from h = 0.2 to 0.025 (6 approached
        // from above); the error at h = 0.05 1.44e-11. With the second node c_2 = 1/5 set to
        // 1 (a mutant the autonomous tests cannot see) they are 5.17 and 2.9e-8.
        let (e, order) = (err(0.05), (err(0.05) / err(0.025)).log2());
        assert!((5.9..6.6).contains(&order), "local order {order}");
        assert!(e < 4.5e-11, "local error {e} at h = 0.05");
    }

    #[test]
    fn the_step_is_fifth_order_and_the_dense_output_fourth() {
        // One step of size h on x' = -x from 1: local error C h^6 for the step
        // (5th order), C h^5 for the dense output at mid-step (4th order); halving
        // h divides them by ~64 and ~32 (convergence orders, Hairer et al. II.3).
        let err = |h: f64| {
            let tol = Tolerances { rtol: 1.0, atol: 1e9, nominals: vec![1.0] };
            let mut ode = Decay { k: 1.0, level: 0.0, rhs_calls: 0 };
            let mut st = Stats::default();
            let mut s = Dopri::start(&mut ode, &Start { t: 0.0, x: &[1.0], tol: &tol, hint: h, span: h, f0: None }, &mut st).unwrap();
            assert!(s.step(&mut ode, Some(h), &mut st).unwrap());
            let mut mid = [0.0];
            s.dense(0.5 * h, &mut mid);
            ((s.x()[0] - (-h).exp()).abs(), (mid[0] - (-0.5 * h).exp()).abs())
        };
        let (a, b) = (err(0.2), err(0.1));
        let (step, dense) = ((a.0 / b.0).log2(), (a.1 / b.1).log2());
        assert!((step - 6.0).abs() < 0.3, "step local order {step}");
        assert!((dense - 5.0).abs() < 0.3, "dense local order {dense}");
    }
}
