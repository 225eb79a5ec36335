//! Signal processing on recorded samples: placing samples in the 4-stroke cycle,
//! choosing the analysed window, statistics that skip non-finite values,
//! derivatives on non-uniform samples, and the windowed FFT spectrum in engine
//! orders.
//!
//! Cycle angle (docs/model.md sec. 1): `phi = theta` in degrees, unwrapped, 0 at
//! firing TDC; cycle k spans `phi` in `[720 k - 360, 720 k + 360)` and the cycle
//! angle is `phi - 720 k` in -360..360 (suction -360..-180, compression -180..0,
//! power 0..180, exhaust 180..360).
//!
//! Spectrum: the signal is resampled (linear interpolation) on a uniform grid in
//! crank angle over the analysed whole cycles, its mean removed, a Hann window
//! applied and the amplitude spectrum `A_k = 2 |X_k| / sum(w)` taken (the
//! coherent-gain correction that makes a sinusoid of amplitude A read A at its
//! bin). Over `n` whole cycles (2n revolutions) bin k is engine order `k / (2 n)`,
//! so half orders fall on bins exactly and a Hann window leaks nothing into the
//! bins two away: orders 0.5 and 1 read exactly even with 2 cycles.
//!
//! Architecture invariant: pure functions; never panics on NaN, empty or
//! non-monotonic input (such samples are skipped).

use rustfft::{num_complex::Complex, FftPlanner};

/// Degrees of crank angle in a 4-stroke cycle.
pub const CYCLE_DEG: f64 = 720.0;

/// Cycle index and cycle angle (-360..360 deg) of an unwrapped crank angle in degrees.
pub fn cycle_of(phi_deg: f64) -> (i64, f64) {
    let k = ((phi_deg + 360.0) / CYCLE_DEG).floor();
    (k as i64, phi_deg - CYCLE_DEG * k)
}

/// The analysed window: a contiguous run of samples and its angle span.
#[derive(Debug, Clone)]
pub struct Window {
    /// Sample index range in the table.
    pub rows: std::ops::Range<usize>,
    /// Unwrapped crank angle at the window start and end [deg].
    pub phi_start: f64,
    pub phi_end: f64,
    /// Number of whole cycles in the window (0 when only a partial cycle exists).
    pub whole_cycles: usize,
    /// Index of the first cycle in the window.
    pub first_cycle: i64,
}

/// Chooses the last `n` complete cycles in `phi` (unwrapped crank angle, deg,
/// NaN allowed). A cycle is complete when samples reach within `tol` of both
/// its ends, `tol` = 1.5 x the largest angle step inside it (at least 0.5 deg).
/// With fewer complete cycles than asked, takes those there are; with none,
/// takes all samples (a partial cycle, `whole_cycles = 0`). `None` when there
/// are fewer than two finite samples.
pub fn choose_window(phi: &[f64], n: usize) -> Option<Window> {
    let finite: Vec<usize> = (0..phi.len()).filter(|&i| phi[i].is_finite()).collect();
    if finite.len() < 2 {
        return None;
    }
    let first = finite[0];
    let last = *finite.last().unwrap_or(&first);
    let (k_lo, _) = cycle_of(phi[first]);
    let (k_hi, _) = cycle_of(phi[last]);
    let mut complete = Vec::new();
    for k in k_lo..=k_hi {
        let (a, b) = (CYCLE_DEG * k as f64 - 360.0, CYCLE_DEG * k as f64 + 360.0);
        let inside: Vec<usize> = finite
            .iter()
            .copied()
            .filter(|&i| phi[i] >= a - 5.0 && phi[i] <= b + 5.0)
            .collect();
        if inside.len() < 8 {
            continue;
        }
        let mut max_step: f64 = 0.0;
        for w in inside.windows(2) {
            max_step = max_step.max((phi[w[1]] - phi[w[0]]).abs());
        }
        let tol = (1.5 * max_step).max(0.5);
        let lo = inside.iter().map(|&i| phi[i]).fold(f64::INFINITY, f64::min);
        let hi = inside
            .iter()
            .map(|&i| phi[i])
            .fold(f64::NEG_INFINITY, f64::max);
        if lo <= a + tol && hi >= b - tol && max_step < 30.0 {
            complete.push(k);
        }
    }
    // Keep only the trailing run of consecutive complete cycles.
    let mut chosen: Vec<i64> = Vec::new();
    for &k in complete.iter().rev() {
        if chosen.len() >= n.max(1) {
            break;
        }
        if let Some(&prev) = chosen.last() {
            if prev != k + 1 {
                break;
            }
        }
        chosen.push(k);
    }
    chosen.reverse();
    if let (Some(&k0), Some(&k1)) = (chosen.first(), chosen.last()) {
        let (a, b) = (CYCLE_DEG * k0 as f64 - 360.0, CYCLE_DEG * k1 as f64 + 360.0);
        // Rows: from the last sample at or before a to the first at or after b.
        let mut start = first;
        let mut end = last;
        for &i in &finite {
            if phi[i] <= a {
                start = i;
            }
        }
        for &i in finite.iter().rev() {
            if phi[i] >= b {
                end = i;
            }
        }
        if start > end {
            return None;
        }
        return Some(Window {
            rows: start..end + 1,
            phi_start: a,
            phi_end: b,
            whole_cycles: chosen.len(),
            first_cycle: k0,
        });
    }
    Some(Window {
        rows: first..last + 1,
        phi_start: phi[first],
        phi_end: phi[last],
        whole_cycles: 0,
        first_cycle: k_lo,
    })
}

/// Min and max of the finite values, with the index of each.
pub fn min_max(x: &[f64]) -> Option<((usize, f64), (usize, f64))> {
    let mut lo: Option<(usize, f64)> = None;
    let mut hi: Option<(usize, f64)> = None;
    for (i, &v) in x.iter().enumerate() {
        if !v.is_finite() {
            continue;
        }
        if lo.is_none_or(|(_, l)| v < l) {
            lo = Some((i, v));
        }
        if hi.is_none_or(|(_, h)| v > h) {
            hi = Some((i, v));
        }
    }
    Some((lo?, hi?))
}

/// The extremum of the parabola through the sample `i` and its two neighbours
/// (abscissa `x`, e.g. the crank angle; values `y`): `(x, y)` of the vertex, so
/// that a peak between two output points is not cut by the sampling (for a
/// smooth peak the sampled value is off by `O(dx^2)`, the vertex by `O(dx^3)`).
/// Falls back to the sample itself within two samples of the ends of the data,
/// next to non-finite values, where the abscissa does not advance, when the
/// sample is not an extremum of the three (then there is no vertex between its
/// neighbours), and where the signal is not smooth there: the curvature of the
/// three points must agree within a factor of [`VERTEX_CURVATURE_RATIO`] with
/// that of the three points on either side (a film that jumps at a reversal,
/// as the thesis ring model's does at the dead centres, would otherwise give a
/// parabola far below its lowest sample). The vertex always lies between the
/// neighbours.
pub fn vertex(x: &[f64], y: &[f64], i: usize) -> (f64, f64) {
    let sample = (x[i], y[i]);
    if i < 2 || i + 2 >= x.len().min(y.len()) {
        return sample;
    }
    if ![x[i - 2], x[i + 2], y[i - 2], y[i + 2]].iter().all(|v| v.is_finite()) {
        return sample;
    }
    let (x0, x1, x2) = (x[i - 1], x[i], x[i + 1]);
    let (y0, y1, y2) = (y[i - 1], y[i], y[i + 1]);
    if ![x0, x1, x2, y0, y1, y2].iter().all(|v| v.is_finite()) || !(x0 < x1 && x1 < x2) {
        return sample;
    }
    let is_max = y1 >= y0 && y1 >= y2;
    let is_min = y1 <= y0 && y1 <= y2;
    if !(is_max || is_min) {
        return sample;
    }
    // Newton form: y = y1 + b (t - x1) + c (t - x1)^2 through the three points
    let (s0, s2) = ((y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1));
    let c = (s2 - s0) / (x2 - x0);
    if c == 0.0 || !c.is_finite() {
        return sample;
    }
    // the curvature (second divided difference) of the stencils beside this one
    let curvature = |k: usize| ((y[k + 1] - y[k]) / (x[k + 1] - x[k]) - (y[k] - y[k - 1]) / (x[k] - x[k - 1])) / (x[k + 1] - x[k - 1]);
    let smooth = |ck: f64| ck.is_finite() && ck * c > 0.0 && (ck / c) <= VERTEX_CURVATURE_RATIO && (c / ck) <= VERTEX_CURVATURE_RATIO;
    if !(x[i - 2] < x0 && x2 < x[i + 2]) || !smooth(curvature(i - 1)) || !smooth(curvature(i + 1)) {
        return sample;
    }
    let b = s0 + c * (x1 - x0);
    let dt = (-b / (2.0 * c)).clamp(x0 - x1, x2 - x1);
    (x1 + dt, y1 + b * dt + c * dt * dt)
}

/// How far the curvature beside an extremum may differ from the curvature at it
/// for [`vertex`] to refine it. A smooth extremum sampled finely enough to be
/// resolved at all has nearly the same curvature over five samples (a cosine
/// peak 60 deg wide sampled every 2.16 deg: within 3 %); a jump or a kink
/// differs by orders of magnitude (the thesis ring's film at TDC: 450x).
pub const VERTEX_CURVATURE_RATIO: f64 = 4.0;

/// Value of `y` at unwrapped crank angle `target` [deg]: linear interpolation
/// between the bracketing samples, or linear extrapolation from the two nearest
/// when the target lies just outside the samples (the window's ends may).
pub fn at_angle(phi: &[f64], y: &[f64], target: f64) -> Option<f64> {
    let n = phi.len().min(y.len());
    if n < 2 {
        return None;
    }
    let k = match phi[..n].windows(2).position(|w| w[0] <= target && target <= w[1]) {
        Some(k) => k,
        None if target < phi[0] => 0,
        None if target > phi[n - 1] => n - 2,
        None => return None,
    };
    let (a, b) = (phi[k], phi[k + 1]);
    if !(b > a) {
        return None;
    }
    let v = y[k] + (target - a) / (b - a) * (y[k + 1] - y[k]);
    v.is_finite().then_some(v)
}

/// Mean of the piecewise-linear `y(x)` over exactly `[a, b]` (`x` increasing),
/// the ends interpolated, or extrapolated from the two nearest samples when
/// they lie just outside (as [`at_angle`]); intervals with a non-finite end
/// are skipped. A window of whole cycles whose first sample lies a sample
/// after its start is then still averaged over whole cycles: the mean of the
/// samples alone weights the rest of the cycle by the missing slice (1e-3 of
/// the E6 friction powers at a 2.16 deg output step, measured). `None` when
/// `b <= a` or no interval is finite.
pub fn mean_between(x: &[f64], y: &[f64], a: f64, b: f64) -> Option<f64> {
    let n = x.len().min(y.len());
    if !(b > a) || n < 2 {
        return None;
    }
    let (ya, yb) = (at_angle(&x[..n], &y[..n], a)?, at_angle(&x[..n], &y[..n], b)?);
    let mut pts = vec![(a, ya)];
    pts.extend((0..n).filter(|&k| x[k] > a && x[k] < b).map(|k| (x[k], y[k])));
    pts.push((b, yb));
    let (mut area, mut span) = (0.0, 0.0);
    for w in pts.windows(2) {
        let dx = w[1].0 - w[0].0;
        if dx > 0.0 && w[0].1.is_finite() && w[1].1.is_finite() {
            area += 0.5 * (w[0].1 + w[1].1) * dx;
            span += dx;
        }
    }
    (span > 0.0).then(|| area / span)
}

/// Mean of `y` weighted by the abscissa `x` (trapezoid rule, `integral y dx / span`),
/// skipping intervals with a non-finite end. Falls back to the plain mean of the
/// finite values when the abscissa does not advance.
pub fn weighted_mean(x: &[f64], y: &[f64]) -> Option<f64> {
    let (mut area, mut span) = (0.0, 0.0);
    for i in 1..x.len().min(y.len()) {
        let dx = x[i] - x[i - 1];
        if dx > 0.0 && dx.is_finite() && y[i].is_finite() && y[i - 1].is_finite() {
            area += 0.5 * (y[i] + y[i - 1]) * dx;
            span += dx;
        }
    }
    if span > 0.0 {
        return Some(area / span);
    }
    let f: Vec<f64> = y.iter().copied().filter(|v| v.is_finite()).collect();
    (!f.is_empty()).then(|| f.iter().sum::<f64>() / f.len() as f64)
}

/// Trapezoid integral of `y` over `x` (intervals with non-finite ends skipped).
pub fn integral(x: &[f64], y: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 1..x.len().min(y.len()) {
        let t = 0.5 * (y[i] + y[i - 1]) * (x[i] - x[i - 1]);
        if t.is_finite() {
            s += t;
        }
    }
    s
}

/// Second derivative `d2y/dx2` on non-uniform samples by the three-point formula
/// `2 [(y+ - y0)/h+ - (y0 - y-)/h-] / (h+ + h-)` (second order on smooth data);
/// NaN at the ends and where a neighbour is missing or the step is not positive.
pub fn second_derivative(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len().min(y.len());
    let mut d = vec![f64::NAN; n];
    for i in 1..n.saturating_sub(1) {
        let (h1, h2) = (x[i] - x[i - 1], x[i + 1] - x[i]);
        if h1 > 0.0 && h2 > 0.0 {
            d[i] = 2.0 * ((y[i + 1] - y[i]) / h2 - (y[i] - y[i - 1]) / h1) / (h1 + h2);
        }
    }
    d
}

/// Linear interpolation of (x, y) on `grid`; `x` must be increasing over the
/// samples used (non-increasing or non-finite samples are skipped). Values
/// outside the data are held at the end values. `None` with < 2 usable samples.
pub fn resample(x: &[f64], y: &[f64], grid: &[f64]) -> Option<Vec<f64>> {
    let mut px = Vec::with_capacity(x.len());
    let mut py = Vec::with_capacity(x.len());
    for i in 0..x.len().min(y.len()) {
        if x[i].is_finite() && y[i].is_finite() && px.last().is_none_or(|&l| x[i] > l) {
            px.push(x[i]);
            py.push(y[i]);
        }
    }
    if px.len() < 2 {
        return None;
    }
    let mut out = Vec::with_capacity(grid.len());
    let mut j = 0;
    for &g in grid {
        while j + 2 < px.len() && px[j + 1] < g {
            j += 1;
        }
        let v = if g <= px[0] {
            py[0]
        } else if g >= px[px.len() - 1] {
            py[py.len() - 1]
        } else {
            let t = (g - px[j]) / (px[j + 1] - px[j]);
            py[j] + t * (py[j + 1] - py[j])
        };
        out.push(v);
    }
    Some(out)
}

/// Amplitude spectrum in engine orders (see module docs).
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// Engine order of each bin (1 = once per revolution).
    pub orders: Vec<f64>,
    /// Amplitude of each bin, in the signal's unit.
    pub amplitude: Vec<f64>,
    /// Bins per engine order (= revolutions in the record).
    pub bins_per_order: f64,
}

impl Spectrum {
    /// Amplitude at the bin nearest to `order` (None beyond the spectrum).
    pub fn at_order(&self, order: f64) -> Option<f64> {
        let k = (order * self.bins_per_order).round();
        (k >= 0.0 && (k as usize) < self.amplitude.len()).then(|| self.amplitude[k as usize])
    }
}

/// Spectrum of `y(phi)` (phi in degrees of crank angle) over `[phi0, phi1]`,
/// resampled at `n` points (the last point, at phi1, excluded so that a
/// periodic signal wraps seamlessly).
pub fn order_spectrum(phi: &[f64], y: &[f64], phi0: f64, phi1: f64, n: usize) -> Option<Spectrum> {
    if phi1.partial_cmp(&phi0) != Some(std::cmp::Ordering::Greater) || n < 16 {
        return None;
    }
    let step = (phi1 - phi0) / n as f64;
    let grid: Vec<f64> = (0..n).map(|i| phi0 + step * i as f64).collect();
    let s = resample(phi, y, &grid)?;
    let mean = s.iter().sum::<f64>() / n as f64;
    let w: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
        .collect();
    let wsum: f64 = w.iter().sum();
    let mut buf: Vec<Complex<f64>> = s
        .iter()
        .zip(&w)
        .map(|(v, wi)| Complex::new((v - mean) * wi, 0.0))
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let revs = (phi1 - phi0) / 360.0;
    let half = n / 2;
    let amplitude: Vec<f64> = buf[..=half].iter().map(|c| 2.0 * c.norm() / wsum).collect();
    let orders = (0..=half).map(|k| k as f64 / revs).collect();
    Some(Spectrum {
        orders,
        amplitude,
        bins_per_order: revs,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn interpolation_is_exact_for_linear_data_inside_and_just_outside() {
        // y = 3 phi + 1 is reproduced exactly by linear inter- and extrapolation.
        let phi = [0.0, 1.0, 2.5, 4.0];
        let y: Vec<f64> = phi.iter().map(|p| 3.0 * p + 1.0).collect();
        for t in [0.0, 0.3, 2.5, 3.9, 4.0, -0.2, 4.3] {
            assert!((at_angle(&phi, &y, t).unwrap() - (3.0 * t + 1.0)).abs() < 1e-12, "{t}");
        }
        assert!(at_angle(&phi[..1], &y[..1], 0.0).is_none());
    }

    #[test]
    fn the_mean_between_two_angles_covers_exactly_them() {
        // Expected: the mean of a linear y = 3 x + 1 over [a, b] is its value at (a + b) / 2,
        // also when the samples start after a and end before b (extrapolated ends).
        let x: Vec<f64> = (0..10).map(|k| 0.35 + k as f64).collect();
        let y: Vec<f64> = x.iter().map(|t| 3.0 * t + 1.0).collect();
        for (a, b) in [(0.0, 9.5), (1.2, 4.0), (0.35, 9.35)] {
            let m = mean_between(&x, &y, a, b).unwrap();
            assert!((m - (1.5 * (a + b) + 1.0)).abs() < 1e-12, "{a} {b}: {m}");
        }
        // A cosine over one whole period sampled from a third of a step after its start:
        // the mean over the period is 0 to the trapezoid's O(h^2), the samples' own mean is not.
        let h = 2.16;
        let x: Vec<f64> = (0..334).map(|k| h / 3.0 + h * k as f64).collect();
        let y: Vec<f64> = x.iter().map(|t| 1.0 + (t / 720.0 * std::f64::consts::TAU).cos()).collect();
        let exact = mean_between(&x, &y, 0.0, 720.0).unwrap();
        let samples = weighted_mean(&x[..333], &y[..333]).unwrap();
        assert!((exact - 1.0).abs() < 1e-4, "{exact}");
        assert!((samples - 1.0).abs() > 1e-3, "{samples}");
        assert!(mean_between(&x, &y, 5.0, 5.0).is_none());
    }

    #[test]
    fn the_vertex_recovers_a_peak_between_samples() {
        // A parabola is recovered exactly (its own vertex, closed form x = 0.37, y = 2).
        let x: Vec<f64> = (0..7).map(|k| k as f64 * 0.5 - 1.0).collect();
        let y: Vec<f64> = x.iter().map(|t| 2.0 - 3.0 * (t - 0.37f64).powi(2)).collect();
        let (xv, yv) = vertex(&x, &y, 3);
        assert!((xv - 0.37).abs() < 1e-12 && (yv - 2.0).abs() < 1e-12, "{xv} {yv}");
        // A cosine peak at 12.2 deg sampled every 2.16 deg (an E6 pressure peak at
        // 2e-4 s and 1800 rpm): the sample is off by up to 1 - cos(w 1.08 deg) of the
        // peak, the vertex (measured) by less than a hundredth of that; the minimum alike.
        let x: Vec<f64> = (0..40).map(|k| k as f64 * 2.16).collect();
        let w = 0.05; // rad per deg: a peak some 60 deg wide
        let y: Vec<f64> = x.iter().map(|t| (w * (t - 12.2)).cos()).collect();
        let i = (0..40).max_by(|&a, &b| y[a].partial_cmp(&y[b]).unwrap()).unwrap();
        let (xv, yv) = vertex(&x, &y, i);
        let miss = 1.0 - y[i];
        assert!(miss > 1e-4, "the sample misses the peak by {miss}");
        assert!((yv - 1.0).abs() < miss / 100.0 && (xv - 12.2).abs() < 1e-3, "{xv} {yv}");
        let neg: Vec<f64> = y.iter().map(|v| -v).collect();
        let (xm, ym) = vertex(&x, &neg, i);
        assert!((ym + 1.0).abs() < miss / 100.0 && (xm - 12.2).abs() < 1e-3, "{xm} {ym}");
        // no vertex: at the ends, next to NaN, on a slope, or without advancing abscissa
        assert_eq!(vertex(&x, &y, 0), (x[0], y[0]));
        assert_eq!(vertex(&x, &y, 20), (x[20], y[20]));
        let mut holed = y.clone();
        holed[i + 1] = f64::NAN;
        assert_eq!(vertex(&x, &holed, i), (x[i], y[i]));
        assert_eq!(vertex(&[0.0, 0.0, 1.0], &[0.0, 1.0, 0.0], 1), (0.0, 1.0));
        // within two samples of an end there is no stencil beside the extremum
        assert_eq!(vertex(&x, &y, 1), (x[1], y[1]));
        // a kink (-|t| sampled off-centre): the curvature beside it is zero, no vertex
        let (xs, ys) = ([-2.7, -1.7, -0.7, 0.3, 1.3, 2.3, 3.3], [-2.7, -1.7, -0.7, -0.3, -1.3, -2.3, -3.3]);
        assert_eq!(vertex(&xs, &ys, 3), (0.3, -0.3));
        // the thesis ring's smallest film at firing TDC (an E6 run's samples every
        // 2.15 deg, um): the film jumps at the reversal; the minimum is the sample
        let xs = [2873.215, 2875.370, 2877.524, 2879.678, 2881.833, 2883.987, 2886.142];
        let ys = [0.17871, 0.17154, 0.16549, 0.16015, 0.47659, 0.60289, 0.77042];
        assert_eq!(vertex(&xs, &ys, 3), (2879.678, 0.16015));
    }

    use super::*;

    // Expected: the cycle definition of docs/model.md sec. 1 (-360 starts suction).
    #[test]
    fn cycle_angle_convention() {
        assert_eq!(cycle_of(0.0), (0, 0.0));
        assert_eq!(cycle_of(-360.0), (0, -360.0));
        assert_eq!(cycle_of(360.0), (1, -360.0));
        assert_eq!(cycle_of(1000.0), (1, 280.0));
        assert_eq!(cycle_of(-400.0), (-1, 320.0));
    }

    // Expected: a sinusoid sin(2 pi x) has d2/dx2 = -(2 pi)^2 sin; three-point error O(h^2).
    #[test]
    fn second_derivative_of_sine() {
        let x: Vec<f64> = (0..200)
            .map(|i| i as f64 * 0.005 + 0.001 * ((i * 7) % 3) as f64)
            .collect();
        let y: Vec<f64> = x
            .iter()
            .map(|v| (2.0 * std::f64::consts::PI * v).sin())
            .collect();
        let d = second_derivative(&x, &y);
        let k2 = (2.0 * std::f64::consts::PI).powi(2);
        for i in 1..199 {
            assert!(
                (d[i] + k2 * y[i]).abs() < 0.05 * k2,
                "i={i} {} {}",
                d[i],
                -k2 * y[i]
            );
        }
    }

    // Expected: amplitude 3 at order 0.5 and 1.5 at order 2 of the synthetic signal.
    #[test]
    fn spectrum_reads_half_orders() {
        let phi: Vec<f64> = (0..=1440).map(|i| i as f64 - 360.0).collect();
        let y: Vec<f64> = phi
            .iter()
            .map(|p| {
                10.0 + 3.0 * (p.to_radians() / 2.0).cos() + 1.5 * (2.0 * p.to_radians() + 0.3).sin()
            })
            .collect();
        let s = order_spectrum(&phi, &y, -360.0, 1080.0, 1440).unwrap();
        assert!((s.at_order(0.5).unwrap() - 3.0).abs() < 1e-9);
        assert!((s.at_order(2.0).unwrap() - 1.5).abs() < 1e-9);
        assert!(s.at_order(3.0).unwrap() < 1e-9);
    }

    // Expected: two full cycles recorded from -400 to 1100 deg are cycles 0 and 1.
    #[test]
    fn window_picks_last_complete_cycles() {
        let phi: Vec<f64> = (0..1500).map(|i| i as f64 - 400.0).collect();
        let w = choose_window(&phi, 2).unwrap();
        assert_eq!((w.whole_cycles, w.first_cycle), (2, 0));
        assert_eq!((w.phi_start, w.phi_end), (-360.0, 1080.0));
        let w1 = choose_window(&phi, 1).unwrap();
        assert_eq!((w1.whole_cycles, w1.first_cycle), (1, 1));
        let partial: Vec<f64> = (0..300).map(|i| i as f64).collect();
        assert_eq!(choose_window(&partial, 2).unwrap().whole_cycles, 0);
        assert!(choose_window(&[f64::NAN, 1.0], 2).is_none());
    }
}
