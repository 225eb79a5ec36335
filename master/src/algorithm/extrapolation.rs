//! Input extrapolation: the accepted history of every coupling output and
//! the polynomial of order `p` (0, 1, 2) through its last `p + 1` points.
//!
//! The polynomial is built in Newton form over the actual (variable) step
//! sizes and returned as Taylor coefficients at the newest point; the order
//! is lowered while the history is too short. For a coupled system without
//! algebraic loops whose units solve their own equations exactly, the local
//! coupling error is O(h^(p+2)) and the global error O(h^(p+1)) (Kübler and
//! Schiehlen, "Two methods of simulator coupling", Math. Comput. Model. Dyn.
//! Syst. 6(2), 2000; Arnold, Clauss, Schierz, "Error analysis and error
//! estimates for co-simulation in FMI for model exchange and co-simulation
//! V2.0", Arch. Mech. Eng. 60(1), 2013). How the polynomial reaches a unit
//! (input derivatives or the midpoint value) is [`super::step`]'s business.
//!
//! Architecture invariant: pure arithmetic on stored values; never calls a
//! unit and never allocates per step.

/// The last accepted communication points (at most three).
pub(super) struct History {
    /// Newest first: (time, outputs of every unit).
    pub(super) points: Vec<(f64, Vec<Vec<f64>>)>,
    /// How many of `points` hold accepted values.
    pub(super) len: usize,
}

impl History {
    /// An empty history for outputs shaped like `out`.
    pub(super) fn new(out: &[Vec<f64>]) -> History {
        History {
            points: (0..3).map(|_| (0.0, out.to_vec())).collect(),
            len: 0,
        }
    }

    /// The newest point's outputs.
    pub(super) fn newest(&self) -> &[Vec<f64>] {
        &self.points[0].1
    }

    pub(super) fn push(&mut self, t: f64, out: &[Vec<f64>]) {
        // Rotate the oldest buffer to the front and overwrite it (no allocation).
        self.points.rotate_right(1);
        let slot = &mut self.points[0];
        slot.0 = t;
        for (d, s) in slot.1.iter_mut().zip(out) {
            d.copy_from_slice(s);
        }
        self.len = (self.len + 1).min(self.points.len());
    }

    /// Move the points before the newest of output `o` of unit `u` by `d`:
    /// after a jump of `d` in the last step, the polynomial through them
    /// keeps its derivatives and passes through the value after the jump.
    pub(super) fn shift_older(&mut self, u: usize, o: usize, d: f64) {
        for k in 1..self.len {
            self.points[k].1[u][o] += d;
        }
    }

    /// Taylor coefficients `(c1, c2)` of `P(t0 + tau) = y0 + c1 tau + c2 tau^2` for
    /// output `o` of unit `u`, order at most `p`.
    pub(super) fn poly(&self, u: usize, o: usize, p: usize) -> (f64, f64) {
        let p = p.min(self.len.saturating_sub(1));
        if p == 0 {
            return (0.0, 0.0);
        }
        let (t0, y0) = (self.points[0].0, self.points[0].1[u][o]);
        let (t1, y1) = (self.points[1].0, self.points[1].1[u][o]);
        if !(t0 > t1) {
            // Two points at one time (a step below the time's resolution) define no slope.
            return (0.0, 0.0);
        }
        let f01 = (y0 - y1) / (t0 - t1);
        if p == 1 {
            return (f01, 0.0);
        }
        let (t2, y2) = (self.points[2].0, self.points[2].1[u][o]);
        if !(t1 > t2) {
            return (f01, 0.0);
        }
        let f12 = (y1 - y2) / (t1 - t2);
        let f012 = (f01 - f12) / (t0 - t2);
        (f01 + f012 * (t0 - t1), f012)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newton_extrapolation_is_exact_for_quadratics() {
        // A quadratic through three unevenly spaced points is reproduced exactly by
        // the order-2 polynomial: y = 1 + 2 t + 3 t^2 at t = 0.5 (newest), 0.3, 0.0.
        let f = |t: f64| 1.0 + 2.0 * t + 3.0 * t * t;
        let mut h = History::new(&[vec![0.0]]);
        for t in [0.0, 0.3, 0.5] {
            h.push(t, &[vec![f(t)]]);
        }
        let (c1, c2) = h.poly(0, 0, 2);
        // Taylor at t0 = 0.5: c1 = f'(0.5) = 2 + 6*0.5 = 5, c2 = f''/2 = 3.
        assert!(
            (c1 - 5.0).abs() < 1e-12 && (c2 - 3.0).abs() < 1e-12,
            "{c1} {c2}"
        );
        let (l1, _) = h.poly(0, 0, 1);
        // Linear: slope of the chord through (0.3, f(0.3)) and (0.5, f(0.5)).
        assert!((l1 - (f(0.5) - f(0.3)) / 0.2).abs() < 1e-12);
    }

    #[test]
    fn order_is_lowered_while_the_history_is_short() {
        // Two points: order 2 asked, order 1 given (the chord); one point: order 0.
        let mut h = History::new(&[vec![0.0]]);
        h.push(0.0, &[vec![1.0]]);
        assert_eq!(h.poly(0, 0, 2), (0.0, 0.0));
        h.push(0.5, &[vec![2.0]]);
        assert_eq!(h.poly(0, 0, 2), (2.0, 0.0));
    }
}

/// The newest point, the history's shift at a jump and points at one time (cases the first tests
/// left open, found by mutation testing).
#[cfg(test)]
mod jump_tests {
    use super::*;

    #[test]
    fn the_newest_point_is_the_last_pushed() {
        let mut h = History::new(&[vec![0.0, 0.0], vec![0.0]]);
        h.push(0.0, &[vec![1.0, 2.0], vec![3.0]]);
        h.push(0.1, &[vec![4.0, 5.0], vec![6.0]]);
        assert_eq!(h.newest(), &[vec![4.0, 5.0], vec![6.0]]);
    }

    #[test]
    fn a_shift_at_a_jump_keeps_the_slope_of_the_signal() {
        // y = 1 + 2 t at t = 0, 0.25, 0.5, then a jump of +5 in the last step:
        // y(0.75) = 1 + 1.5 + 5 = 7.5. Moving the older points by the jump, the
        // quadratic through the last three is 6 + 2 t again: slope 2, curvature 0
        // (unshifted, the chord to 7.5 would have the slope (7.5 - 2) / 0.25 = 22).
        let y = |t: f64| 1.0 + 2.0 * t;
        let mut h = History::new(&[vec![0.0]]);
        for t in [0.0, 0.25, 0.5] {
            h.push(t, &[vec![y(t)]]);
        }
        h.push(0.75, &[vec![y(0.75) + 5.0]]);
        h.shift_older(0, 0, 5.0);
        assert_eq!(h.poly(0, 0, 2), (2.0, 0.0));
        assert_eq!(h.poly(0, 0, 1), (2.0, 0.0));
    }

    #[test]
    fn points_at_one_time_define_no_slope() {
        // A step below the time's resolution leaves two points at one time: no
        // finite divided difference, so the order drops (0 for the newest pair,
        // 1 for the older pair) instead of an infinite or NaN coefficient.
        let mut h = History::new(&[vec![0.0]]);
        h.push(1.0, &[vec![1.0]]);
        h.push(1.0, &[vec![2.0]]);
        assert_eq!(h.poly(0, 0, 2), (0.0, 0.0));
        let mut h = History::new(&[vec![0.0]]);
        h.push(1.0, &[vec![1.0]]);
        h.push(1.0, &[vec![2.0]]);
        h.push(1.5, &[vec![3.0]]);
        assert_eq!(h.poly(0, 0, 2), (2.0, 0.0));
    }

    #[test]
    fn a_quadratic_off_a_zero_time_is_reproduced() {
        // y = 1 + 2 t + 3 t^2 at t = 0.25, 0.5, 1 (binary fractions, no point at
        // t = 0): Taylor at t0 = 1 is c1 = y'(1) = 8, c2 = y''/2 = 3, exactly.
        let y = |t: f64| 1.0 + 2.0 * t + 3.0 * t * t;
        let mut h = History::new(&[vec![0.0]]);
        for t in [0.25, 0.5, 1.0] {
            h.push(t, &[vec![y(t)]]);
        }
        assert_eq!(h.poly(0, 0, 2), (8.0, 3.0));
    }
}
