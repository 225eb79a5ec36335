//! Adaptive settling of a cyclic run (`settle_tolerance`, [`crate::scenario`]):
//! decide from the accepted points when a periodic steady state is reached.
//!
//! Each settling cycle (one `period` of the cycle variable, as the scenario's
//! `cycle_period` says: 4 pi of a four-stroke engine's crank angle) is
//! sampled at `samples` equally spaced cycle angles by linear interpolation
//! between accepted communication points. When a cycle is complete it is
//! compared with the previous one: for every signal the largest difference at
//! equal cycle angle, relative to the signal's largest magnitude over the
//! cycle, and the largest of those over the signals (the same measure as the
//! engine report's `cycle_to_cycle`). Settling ends when that difference is at
//! most the tolerance (after at least `min_cycles` cycles; two are needed for a
//! comparison) or after `max_cycles` cycles (not converged: the caller warns).
//!
//! With an energy criterion ([`Settling::with_energy`]) the last two values of
//! each point are a kinetic energy and a cumulative work (e.g. the gas work on
//! the piston): a cycle also has to change the kinetic energy by at most
//! `tolerance` times the work done over it. Both are interpolated at the exact
//! cycle boundaries (the kinetic energy swings by far more within a cycle than
//! it may change from one cycle to the next), so a cycle ends at the first
//! point at or past its end angle.
//!
//! Must never: touch an FMU, or decide on anything but whole cycles.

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
    /// With the energy criterion: the change of kinetic energy over the last
    /// settling cycle relative to the work done over it.
    pub kinetic_energy_change: Option<f64>,
}

/// The periodic-steady-state test, fed with every accepted point.
#[derive(Clone, Debug)]
pub struct Settling {
    tolerance: f64,
    min_cycles: u32,
    max_cycles: u32,
    samples: usize,
    /// The growth of the cycle variable over one cycle.
    period: f64,
    cycle_start: f64,
    done: u32,
    prev: Option<Vec<Vec<f64>>>,
    cur: Vec<Vec<f64>>,
    last: Option<(f64, Vec<f64>)>,
    /// Energy criterion: tolerance, and (kinetic energy, work) at the current cycle's start.
    energy: Option<(f64, Option<(f64, f64)>)>,
}

impl Settling {
    /// Settling from `start_angle` in cycles of `period`, comparing `n_signals`
    /// signals on `samples` points per cycle; `min_cycles` is raised to 2 (one comparison).
    pub fn new(start_angle: f64, period: f64, n_signals: usize, samples: usize, tolerance: f64, min_cycles: u32, max_cycles: u32) -> Settling {
        Settling {
            period,
            tolerance,
            min_cycles: min_cycles.max(2),
            max_cycles: max_cycles.max(2),
            samples: samples.max(2),
            cycle_start: start_angle,
            done: 0,
            prev: None,
            cur: vec![Vec::with_capacity(samples); n_signals],
            last: None,
            energy: None,
        }
    }

    /// Also require `|Delta KE| <= tolerance * |Delta W|` per cycle; the points
    /// then carry the kinetic energy and the cumulative work after the signals.
    pub fn with_energy(mut self, tolerance: f64) -> Settling {
        self.energy = Some((tolerance, None));
        self
    }

    /// Kinetic energy and work of a point (the last two values), if the energy criterion is on.
    fn energy_of(&self, values: &[f64]) -> Option<(f64, f64)> {
        let n = self.cur.len();
        (self.energy.is_some() && values.len() >= n + 2).then(|| (values[n], values[n + 1]))
    }

    /// The fewest settling cycles this test can take (for progress estimates).
    pub fn min_cycles(&self) -> u32 {
        self.min_cycles
    }

    /// Whether settling may end at a point at `angle` (the next [`Settling::point`]
    /// may return a verdict): only once the angle has reached the current
    /// cycle's last sample (a cycle ends when its samples are complete), and
    /// with the energy criterion its end (the criterion's values are taken
    /// there). The same sample angle as [`Settling::point`]'s, to the bit.
    pub fn may_end_at(&self, angle: f64) -> bool {
        let k = if self.energy.is_some() { self.samples } else { self.samples - 1 };
        let grid = self.cycle_start + self.period * k as f64 / self.samples as f64;
        !self.cur.is_empty() && self.last.is_some() && grid <= angle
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
                let e0 = self.energy_of(values);
                if let Some((_, start)) = self.energy.as_mut() {
                    *start = e0;
                }
            }
            self.last = Some((angle, values.to_vec()));
            return None;
        };
        let mut verdict = None;
        while verdict.is_none() {
            let k = self.cur[0].len().min(self.samples);
            let grid = self.cycle_start + self.period * k as f64 / self.samples as f64;
            let crossed = grid <= angle && angle > a0;
            let w = if crossed { ((grid - a0) / (angle - a0)).clamp(0.0, 1.0) } else { 0.0 };
            let lerp = |i: usize| v0[i] + w * (values[i] - v0[i]);
            if k == self.samples {
                if self.energy.is_none() {
                    verdict = self.finish_cycle(None);
                    continue;
                }
                // The energy criterion needs the values at the cycle end itself.
                if !crossed {
                    break;
                }
                let n = self.cur.len();
                let end = (values.len() >= n + 2).then(|| (lerp(n), lerp(n + 1)));
                verdict = self.finish_cycle(end);
                continue;
            }
            if !crossed {
                break;
            }
            for (i, c) in self.cur.iter_mut().enumerate() {
                c.push(v0[i] + w * (values[i] - v0[i]));
            }
            if k == 0 {
                let n = self.cur.len();
                let e0 = (values.len() >= n + 2).then(|| (lerp(n), lerp(n + 1)));
                if let Some((_, start)) = self.energy.as_mut() {
                    *start = e0;
                }
            }
        }
        // The last point's buffer, overwritten (no allocation per point).
        let mut last = v0;
        last.clear();
        last.extend_from_slice(values);
        self.last = Some((angle, last));
        verdict
    }

    /// A complete cycle (with the kinetic energy and work at its end when the
    /// energy criterion is on): compare with the previous one, then end or go on.
    fn finish_cycle(&mut self, energy_end: Option<(f64, f64)>) -> Option<SettleReport> {
        self.done += 1;
        let kinetic_energy_change = match (self.energy, energy_end) {
            (Some((_, Some((ke0, w0)))), Some((ke1, w1))) => {
                let dw = (w1 - w0).abs();
                Some(if dw > 0.0 { (ke1 - ke0).abs() / dw } else { f64::INFINITY })
            }
            (Some(_), _) => Some(f64::INFINITY),
            (None, _) => None,
        };
        let fresh = vec![Vec::with_capacity(self.samples); self.cur.len()];
        let cur = std::mem::replace(&mut self.cur, fresh);
        self.cycle_start += self.period;
        let compared = self.prev.as_ref().map(|prev| difference(prev, &cur));
        self.prev = Some(cur);
        let (difference, signal) = compared.unwrap_or((f64::INFINITY, 0));
        let energy_ok = match (self.energy, kinetic_energy_change) {
            (Some((tol, _)), Some(c)) => c <= tol,
            _ => true,
        };
        let converged = difference <= self.tolerance && energy_ok;
        let end = (self.done >= self.min_cycles && converged) || self.done >= self.max_cycles;
        end.then_some(SettleReport { cycles: self.done, difference, signal, converged, end_angle: self.cycle_start, kinetic_energy_change })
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

    /// The four-stroke cycle the tests were written for; [`other_periods_scale_the_cycle`] another.
    const CYCLE: f64 = 4.0 * std::f64::consts::PI;

    #[test]
    fn settling_ends_only_where_it_says_it_may() {
        // Points at uneven spacings (0.7 to 1.3 of 0.01 rad, a fixed pattern) of a
        // signal that never repeats (y = angle), so settling ends at max_cycles = 3,
        // with and without the energy criterion: `may_end_at` is true at the point
        // that ends it, and false before the cycle's last sample (2 deg before the
        // end of a 720 deg cycle of 360 samples; with the energy criterion, before
        // the end itself), so the master reads the recorded outputs only near a
        // cycle's end while settling.
        for energy in [false, true] {
            let mut s = Settling::new(0.0, CYCLE, 1, 360, 1e-3, 2, 3);
            if energy {
                s = s.with_energy(1e-3);
            }
            let (mut a, mut k) = (0.0f64, 0u32);
            let (mut may, mut cycle_end) = (0u32, CYCLE);
            let verdict = loop {
                let values = [a, 0.5 * a, a];
                let vals = if energy { &values[..] } else { &values[..1] };
                let says = s.may_end_at(a);
                let last_sample = cycle_end - if energy { 0.0 } else { CYCLE / 360.0 };
                if a < last_sample - 1e-12 {
                    assert!(!says, "energy {energy}: may end at {a}, before {last_sample}");
                }
                may += says as u32;
                if let Some(r) = s.point(a, vals) {
                    assert!(says, "energy {energy}: ended at {a} where it said it would not");
                    break r;
                }
                if a >= cycle_end {
                    cycle_end += CYCLE;
                }
                k += 1;
                a += 0.01 * (0.7 + 0.6 * f64::from(k % 7) / 6.0);
            };
            assert_eq!(verdict.cycles, 3, "energy {energy}");
            // A point or two per cycle end at these spacings (2 deg = 0.035 rad): 3 to 12 in all.
            assert!((3..=12).contains(&may), "energy {energy}: {may} points where it may end");
        }
    }

    /// Feed `y(angle)` at points spaced `da` from angle 0 until settling ends.
    fn run(tol: f64, min: u32, max: u32, da: f64, y: impl Fn(f64) -> f64) -> SettleReport {
        let mut s = Settling::new(0.0, CYCLE, 1, 360, tol, min, max);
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

    /// Feed a signal plus (kinetic energy, work) from `e(angle)` until settling ends.
    fn run_energy(tol_e: f64, da: f64, e: impl Fn(f64) -> (f64, f64)) -> SettleReport {
        let mut s = Settling::new(0.0, CYCLE, 1, 360, 1e-2, 1, 20).with_energy(tol_e);
        let mut a = 0.0;
        loop {
            let (ke, w) = e(a);
            if let Some(r) = s.point(a, &[(a / 2.0).sin(), ke, w]) {
                return r;
            }
            a += da;
            assert!(a < 100.0 * CYCLE, "never ended");
        }
    }

    #[test]
    fn the_energy_criterion_waits_for_the_kinetic_energy_to_stop_drifting() {
        // The signal is periodic from the start, but the kinetic energy drifts by
        // d_n = 100 e^{-n} J per cycle n (a flywheel run-up) on top of a large
        // periodic swing 1000 sin(a/2) J, while the work per cycle is 500 J.
        // |Delta KE| / W over cycle n (0-based) = 0.2 e^{-n} (the swing cancels at
        // equal cycle angle): below 1e-3 first for n = 6 (0.2 e^-6 = 4.96e-4;
        // n = 5 gives 1.35e-3), i.e. after 7 cycles.
        let ke = |a: f64| {
            let c = a / CYCLE;
            // integral of 100 e^{-c} dc = 100 (1 - e^{-c}): its change over cycle n is 100 e^{-n} (1 - 1/e).
            1e4 + 1000.0 * (a / 2.0).sin() + 100.0 / (1.0 - (-1.0f64).exp()) * (1.0 - (-c).exp())
        };
        let r = run_energy(1e-3, 0.003, |a| (ke(a), 500.0 * a / CYCLE));
        assert!(r.converged, "{r:?}");
        assert_eq!(r.cycles, 7, "{r:?}");
        let c = r.kinetic_energy_change.unwrap();
        assert!((c - 0.2 * (-6.0f64).exp()).abs() < 1e-5, "{c}");
        assert!((r.end_angle - 7.0 * CYCLE).abs() < 1e-12);
        // Without the energy criterion the same run settles after two cycles.
        let r2 = run(1e-2, 1, 20, 0.003, |a| (a / 2.0).sin());
        assert_eq!(r2.cycles, 2);
        assert!(r2.kinetic_energy_change.is_none());
    }

    #[test]
    fn the_worst_signal_is_named_and_large_steps_are_interpolated() {
        // Two signals, the second one settling slowly; coarse points (larger than
        // the sample spacing 4 pi / 360) are interpolated.
        let mut s = Settling::new(0.0, CYCLE, 2, 360, 1e-9, 1, 3);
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

    #[test]
    fn other_periods_scale_the_cycle() {
        // A signal of period 1 in a variable counted in cycles of 1 (a phase in
        // turns, not an angle): settled after two cycles, ending at exactly 2
        // periods (closed form: the cycle boundaries are start + n * period).
        // Read with the four-stroke 4 pi instead, the same signal repeats 4 pi
        // times per cycle: 4 pi is not a whole number of its periods, so two
        // cycles differ by the phase slip sin(2 pi * 4 pi) ~ 1 and never settle.
        let feed = |period: f64| {
            let mut s = Settling::new(0.0, period, 1, 360, 1e-3, 1, 4);
            let mut a = 0.0;
            loop {
                if let Some(r) = s.point(a, &[(a * std::f64::consts::TAU).sin()]) {
                    return r;
                }
                a += 1e-4;
            }
        };
        let r = feed(1.0);
        assert!(r.converged && r.cycles == 2, "{r:?}");
        assert!((r.end_angle - 2.0).abs() < 1e-12, "{r:?}");
        let r = feed(CYCLE);
        assert!(!r.converged && r.difference > 0.5, "{r:?}");
    }
}
