//! Adaptive settling of a cyclic run (`settle_tolerance`, [`crate::scenario`]):
//! decide from the accepted points when a periodic steady state is reached.
//!
//! Each settling cycle (4 pi of the cycle variable: one four-stroke cycle) is
//! sampled at `samples` equally spaced cycle angles by linear interpolation
//! between accepted communication points. When a cycle is complete it is
//! compared with the previous one: for every signal the largest difference at
//! equal cycle angle, relative to the signal's largest magnitude over the
//! cycle, and the largest of those over the signals (the same measure as the
//! engine report's `cycle_to_cycle`). Settling ends when that difference is at
//! most the tolerance (after at least `min_cycles` cycles; two are needed for a
//! comparison) or after `max_cycles` cycles (not converged: the caller warns).
//!
//! Must never: touch an FMU, or decide on anything but whole cycles.

use std::f64::consts::PI;

const CYCLE: f64 = 4.0 * PI;

/// How settling ended.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SettleReport {
    /// Settling cycles run.
    pub cycles: u32,
    /// Largest relative difference between the last two settling cycles.
    pub difference: f64,
    /// Index (into the signals) of the signal with that difference.
    pub signal: usize,
    /// Whether the difference met the tolerance.
    pub converged: bool,
    /// Cycle angle at which settling ended (the start of the first recorded cycle).
    pub end_angle: f64,
}

/// The periodic-steady-state test, fed with every accepted point.
#[derive(Clone, Debug)]
pub struct Settling {
    tolerance: f64,
    min_cycles: u32,
    max_cycles: u32,
    samples: usize,
    cycle_start: f64,
    done: u32,
    prev: Option<Vec<Vec<f64>>>,
    cur: Vec<Vec<f64>>,
    last: Option<(f64, Vec<f64>)>,
}

impl Settling {
    /// Settling from `start_angle`, comparing `n_signals` signals on `samples`
    /// points per cycle; `min_cycles` is raised to 2 (one comparison).
    pub fn new(start_angle: f64, n_signals: usize, samples: usize, tolerance: f64, min_cycles: u32, max_cycles: u32) -> Settling {
        Settling {
            tolerance,
            min_cycles: min_cycles.max(2),
            max_cycles: max_cycles.max(2),
            samples: samples.max(2),
            cycle_start: start_angle,
            done: 0,
            prev: None,
            cur: vec![Vec::with_capacity(samples); n_signals],
            last: None,
        }
    }

    /// The fewest settling cycles this test can take (for progress estimates).
    pub fn min_cycles(&self) -> u32 {
        self.min_cycles
    }

    /// An accepted point: the cycle angle and the signals' values there.
    /// Returns the verdict when settling ends at a cycle completed by this point.
    pub fn point(&mut self, angle: f64, values: &[f64]) -> Option<SettleReport> {
        if self.cur.is_empty() {
            return None; // nothing to compare (the scenario requires signals)
        }
        let Some((a0, v0)) = self.last.take() else {
            // The first point: only the sample at the cycle start can lie here.
            if angle == self.cycle_start {
                for (c, &v) in self.cur.iter_mut().zip(values) {
                    c.push(v);
                }
            }
            self.last = Some((angle, values.to_vec()));
            return None;
        };
        let mut verdict = None;
        while verdict.is_none() {
            let k = self.cur[0].len().min(self.samples);
            let grid = self.cycle_start + CYCLE * k as f64 / self.samples as f64;
            if k == self.samples {
                verdict = self.finish_cycle();
                continue;
            }
            if !(grid <= angle) || !(angle > a0) {
                break;
            }
            let w = ((grid - a0) / (angle - a0)).clamp(0.0, 1.0);
            for ((c, &y0), &y1) in self.cur.iter_mut().zip(&v0).zip(values) {
                c.push(y0 + w * (y1 - y0));
            }
        }
        self.last = Some((angle, values.to_vec()));
        verdict
    }

    /// A complete cycle: compare with the previous one, then end or go on.
    fn finish_cycle(&mut self) -> Option<SettleReport> {
        self.done += 1;
        let fresh = vec![Vec::with_capacity(self.samples); self.cur.len()];
        let cur = std::mem::replace(&mut self.cur, fresh);
        self.cycle_start += CYCLE;
        let compared = self.prev.as_ref().map(|prev| difference(prev, &cur));
        self.prev = Some(cur);
        let (difference, signal) = compared.unwrap_or((f64::INFINITY, 0));
        let converged = difference <= self.tolerance;
        let end = (self.done >= self.min_cycles && converged) || self.done >= self.max_cycles;
        end.then_some(SettleReport { cycles: self.done, difference, signal, converged, end_angle: self.cycle_start })
    }
}

/// Largest difference at equal sample between two cycles, relative to each
/// signal's largest magnitude in `cur` (absolute where that is zero), and
/// the signal it belongs to.
fn difference(prev: &[Vec<f64>], cur: &[Vec<f64>]) -> (f64, usize) {
    let mut worst = (0.0, 0);
    for (s, (p, c)) in prev.iter().zip(cur).enumerate() {
        let scale = c.iter().fold(0.0f64, |m, y| m.max(y.abs()));
        let scale = if scale > 0.0 { scale } else { 1.0 };
        // A non-finite sample counts as not settled (f64::max would skip a NaN).
        let d = if p.iter().chain(c).any(|y| !y.is_finite()) {
            f64::INFINITY
        } else {
            p.iter().zip(c).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale
        };
        if d > worst.0 || s == 0 {
            worst = (d, s);
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feed `y(angle)` at points spaced `da` from angle 0 until settling ends.
    fn run(tol: f64, min: u32, max: u32, da: f64, y: impl Fn(f64) -> f64) -> SettleReport {
        let mut s = Settling::new(0.0, 1, 360, tol, min, max);
        let mut a = 0.0;
        loop {
            if let Some(r) = s.point(a, &[y(a)]) {
                return r;
            }
            a += da;
            assert!(a < 100.0 * CYCLE, "never ended");
        }
    }

    #[test]
    fn a_periodic_signal_settles_after_two_cycles() {
        // A strictly periodic signal: the second cycle equals the first up to the
        // interpolation error of sampling between points (linear: (da/2)^2 y''/2).
        let r = run(1e-3, 1, 10, 0.01, |a| 2.0 + (a / 2.0).sin());
        assert!(r.converged && r.cycles == 2, "{r:?}");
        assert!((r.end_angle - 2.0 * CYCLE).abs() < 1e-12);
    }

    #[test]
    fn a_decaying_transient_settles_when_the_cycle_difference_falls_below_the_tolerance() {
        // y = 1 + e^{-a/tau} sin(a): the difference between cycles n and n+1 is at
        // most about e^{-4 pi n/tau} (1 - e^{-4 pi/tau}) (closed form of the
        // envelope), relative to max |y| ~ 1. With tau = 4 pi the cycle difference
        // falls by e each cycle: from (1 - 1/e) e^{-(n-1)} for the n-th comparison.
        let tau = CYCLE;
        let y = |a: f64| 1.0 + (-a / tau).exp() * a.sin();
        let r = run(1e-3, 1, 50, 0.005, y);
        assert!(r.converged, "{r:?}");
        // Smallest n with (1 - 1/e) e^{-(n-1)} <= 1e-3 (n counts comparisons, cycles = n + 1):
        // n - 1 >= ln(632) = 6.45 -> n = 8, 9 cycles. The sampled maximum is a bit
        // below the envelope bound, so one cycle fewer is possible.
        assert!((8..=9).contains(&r.cycles), "{r:?}");
        assert!(r.difference <= 1e-3);
        // A tighter tolerance needs more cycles.
        let r2 = run(1e-5, 1, 50, 0.005, y);
        assert!(r2.converged && r2.cycles > r.cycles, "{r2:?} vs {r:?}");
    }

    #[test]
    fn max_cycles_ends_settling_unconverged_and_the_minimum_is_honoured() {
        // A signal that changes every cycle (a ramp in the angle) never settles.
        let r = run(1e-6, 1, 4, 0.05, |a| 1.0 + a);
        assert!(!r.converged && r.cycles == 4, "{r:?}");
        assert!(r.difference > 0.0 && r.difference.is_finite());
        // Periodic, but at least 5 cycles asked for.
        let r = run(1e-3, 5, 10, 0.05, |a| (a / 2.0).cos());
        assert!(r.converged && r.cycles == 5, "{r:?}");
        // NaN is never settled.
        let r = run(1e-3, 1, 3, 0.05, |_| f64::NAN);
        assert!(!r.converged && r.cycles == 3 && r.difference.is_infinite(), "{r:?}");
    }

    #[test]
    fn the_worst_signal_is_named_and_large_steps_are_interpolated() {
        // Two signals, the second one settling slowly; coarse points (larger than
        // the sample spacing 4 pi / 360) are interpolated.
        let mut s = Settling::new(0.0, 2, 360, 1e-9, 1, 3);
        let mut a: f64 = 0.0;
        let r = loop {
            let v = [(a / 2.0).sin(), (-a / 50.0).exp()];
            if let Some(r) = s.point(a, &v) {
                break r;
            }
            a += 0.3;
        };
        assert_eq!(r.signal, 1, "{r:?}");
        assert!(!r.converged);
    }
}
