//! Cylinder gas pressure of a 4-stroke engine as a function of crank angle
//! (docs/model.md section 3).
//!
//! Angles: `theta` is the unwrapped crank angle [rad] with 0 at firing TDC;
//! the cycle angle `phi = theta mod 4 pi`, reported in -360..360 deg:
//! suction -360..-180, compression -180..0, power 0..180, exhaust 180..360.
//!
//! **Model mode** (default): single-zone first law over the closed cycle,
//! intake valve closing at BDC (-180 deg) and exhaust valve opening at BDC
//! (+180 deg), ideal gas with constant ratio of specific heats `gamma`,
//! adiabatic walls (no wall heat transfer: the Wiebe `heat_release` is the
//! net heat release), heat release by the Wiebe law
//! (Heywood, *Internal Combustion Engine Fundamentals*, eq. 9.23):
//!
//! ```text
//! x_b = 1 - exp(-a ((theta - theta_s)/dtheta)^(m+1)),   theta >= theta_s = -spark_advance
//! dp/dtheta = (gamma - 1)/V * Q dx_b/dtheta - gamma p/V dV/dtheta   (Heywood eq. 9.29 with dQ_wall = 0)
//! ```
//!
//! integrated by RK4 on a 0.1 deg grid and interpolated by cubic Hermite with
//! the exact derivative at the nodes. Gas exchange: after EVO the pressure
//! blows down to `p_exhaust` over `blowdown` (cosine blend); the exhaust
//! stroke is at `p_exhaust`; in the first `overlap` of the suction stroke the
//! pressure blends from `p_exhaust` to `p_intake`. The blends keep the trace
//! continuous, which the master's error control needs.
//!
//! **Calibration** ([`calibrate`]): heat release, start of combustion and burn
//! duration solved (damped Newton) so that the trace meets a peak pressure, its
//! angle and a mean indicated torque at once; the E6 defaults are its result
//! (`e6_data::combustion`, which says why the torque target is what it is).
//!
//! **Table mode**: a CSV of (cycle angle in deg, pressure in Pa) covering one
//! or many whole cycles (the span a multiple of 720 deg), played in sequence
//! and repeated, through a periodic Akima spline.
//!
//! Architecture invariant: plain functions and structs; no FMI types. File
//! reading is here (the table parser) because its errors name file and line.

use crate::akima::Akima;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::Arc;

/// Degrees in one 4-stroke cycle.
pub const CYCLE_DEG: f64 = 720.0;

/// Slider-crank geometry and thermodynamic data of the cylinder.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Cylinder {
    /// Bore [m].
    pub bore: f64,
    /// Stroke [m] (twice the crank radius).
    pub stroke: f64,
    /// Connecting rod length, centre to centre [m].
    pub conrod_length: f64,
    /// Geometric compression ratio (V_max / V_min).
    pub compression_ratio: f64,
}

impl Cylinder {
    /// Swept volume [m^3].
    pub fn displacement(&self) -> f64 {
        PI / 4.0 * self.bore * self.bore * self.stroke
    }
    /// Clearance volume [m^3].
    pub fn clearance_volume(&self) -> f64 {
        self.displacement() / (self.compression_ratio - 1.0)
    }
    /// Piston distance below TDC [m] at crank angle `theta` [rad]: the exact
    /// slider-crank relation `s = r + l - r cos(theta) - sqrt(l^2 - r^2 sin^2(theta))`.
    pub fn piston_distance(&self, theta: f64) -> f64 {
        let r = self.stroke / 2.0;
        let l = self.conrod_length;
        r + l - r * theta.cos() - (l * l - (r * theta.sin()).powi(2)).sqrt()
    }
    /// Cylinder volume [m^3] and its derivative with respect to crank angle [m^3/rad].
    pub fn volume(&self, theta: f64) -> (f64, f64) {
        let r = self.stroke / 2.0;
        let l = self.conrod_length;
        let area = PI / 4.0 * self.bore * self.bore;
        let (s, c) = theta.sin_cos();
        let root = (l * l - (r * s).powi(2)).sqrt();
        let ds = r * s + r * r * s * c / root;
        (self.clearance_volume() + area * self.piston_distance(theta), area * ds)
    }
}

/// Wiebe heat-release law.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Wiebe {
    /// Start of combustion [rad], negative before firing TDC.
    pub start: f64,
    /// Burn duration [rad].
    pub duration: f64,
    /// Efficiency parameter `a` (x_b = 1 - e^-a at the end of the duration).
    pub a: f64,
    /// Form factor `m`.
    pub m: f64,
}

impl Wiebe {
    /// Mass fraction burned at cycle angle `phi` [rad].
    pub fn fraction(&self, phi: f64) -> f64 {
        if phi <= self.start {
            return 0.0;
        }
        let z = (phi - self.start) / self.duration;
        1.0 - (-self.a * z.powf(self.m + 1.0)).exp()
    }
    /// d x_b / d phi [1/rad].
    pub fn rate(&self, phi: f64) -> f64 {
        if phi <= self.start {
            return 0.0;
        }
        let z = (phi - self.start) / self.duration;
        self.a * (self.m + 1.0) / self.duration * z.powf(self.m) * (-self.a * z.powf(self.m + 1.0)).exp()
    }
}

/// Parameters of the single-zone model.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ModelParams {
    pub cylinder: Cylinder,
    pub wiebe: Wiebe,
    /// Net heat released per cycle [J].
    pub heat_release: f64,
    /// Ratio of specific heats.
    pub gamma: f64,
    /// Pressure at intake valve closing (the suction stroke pressure) [Pa].
    pub p_intake: f64,
    /// Exhaust stroke pressure [Pa].
    pub p_exhaust: f64,
    /// Blowdown after EVO [rad].
    pub blowdown: f64,
    /// Exhaust-to-intake transition at the start of suction [rad].
    pub overlap: f64,
}

/// Grid step of the closed-cycle integration [deg].
const GRID_DEG: f64 = 0.1;

/// The single-zone model, with its closed-cycle pressure precomputed.
///
/// The tables never change after [`SingleZone::new`]; they are shared (`Arc`), so
/// that the copy of the unit an FMU state save makes at every macro step copies a
/// pointer, not the tables (measured in the E6 coupled run: the copy was a fifth
/// of the combustion unit's time).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SingleZone {
    pub params: ModelParams,
    /// Pressure at the grid nodes from -180 to +180 deg.
    p: Arc<[f64]>,
    /// dp/dphi [Pa/rad] at the nodes (the ODE right-hand side).
    dp: Arc<[f64]>,
}

impl SingleZone {
    pub fn new(params: ModelParams) -> Self {
        let n = (360.0 / GRID_DEG).round() as usize;
        let h = GRID_DEG.to_radians();
        let mut p = Vec::with_capacity(n + 1);
        let mut dp = Vec::with_capacity(n + 1);
        let mut phi = -PI;
        let mut pk = params.p_intake;
        let rhs = |phi: f64, p: f64| closed_cycle_rate(&params, phi, p);
        for k in 0..=n {
            p.push(pk);
            dp.push(rhs(phi, pk));
            if k == n {
                break;
            }
            let k1 = rhs(phi, pk);
            let k2 = rhs(phi + h / 2.0, pk + h / 2.0 * k1);
            let k3 = rhs(phi + h / 2.0, pk + h / 2.0 * k2);
            let k4 = rhs(phi + h, pk + h * k3);
            pk += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            phi = -PI + (k + 1) as f64 * h;
        }
        SingleZone { params, p: p.into(), dp: dp.into() }
    }

    /// Closed-cycle pressure (IVC at -pi to EVO at +pi) by cubic Hermite.
    fn closed(&self, phi: f64) -> f64 {
        let h = GRID_DEG.to_radians();
        let u = ((phi + PI) / h).clamp(0.0, (self.p.len() - 1) as f64);
        let k = (u.floor() as usize).min(self.p.len() - 2);
        let s = u - k as f64;
        let (y0, y1, d0, d1) = (self.p[k], self.p[k + 1], self.dp[k] * h, self.dp[k + 1] * h);
        let s2 = s * s;
        let s3 = s2 * s;
        (2.0 * s3 - 3.0 * s2 + 1.0) * y0 + (s3 - 2.0 * s2 + s) * d0 + (-2.0 * s3 + 3.0 * s2) * y1 + (s3 - s2) * d1
    }

    /// Cylinder pressure [Pa] at cycle angle `phi` in [-2 pi, 2 pi).
    pub fn pressure(&self, phi: f64) -> f64 {
        let pr = &self.params;
        if phi < -PI {
            let since = phi + 2.0 * PI;
            let w = if since < pr.overlap { 0.5 * (1.0 + (PI * since / pr.overlap).cos()) } else { 0.0 };
            pr.p_intake + (pr.p_exhaust - pr.p_intake) * w
        } else if phi <= PI {
            self.closed(phi)
        } else {
            let since = phi - PI;
            let p_evo = *self.p.last().expect("grid is never empty");
            let w = if since < pr.blowdown { 0.5 * (1.0 + (PI * since / pr.blowdown).cos()) } else { 0.0 };
            pr.p_exhaust + (p_evo - pr.p_exhaust) * w
        }
    }

    /// Peak pressure [Pa] and its cycle angle [rad]: the largest grid node,
    /// refined by the root of dp/dphi between its neighbours (the node
    /// derivatives are the ODE right-hand side, linear interpolation of them
    /// locates the maximum to O(h^2), then the Hermite trace gives its value).
    pub fn peak(&self) -> (f64, f64) {
        let (k, p) = self.p.iter().enumerate().fold((0, f64::MIN), |acc, (k, &p)| if p > acc.1 { (k, p) } else { acc });
        let h = GRID_DEG.to_radians();
        let at = -PI + k as f64 * h;
        if k == 0 || k + 1 >= self.p.len() {
            return (p, at);
        }
        // dp changes sign around the maximum: between k-1 and k, or k and k+1.
        let (a, b, da, db) = if self.dp[k] > 0.0 { (at, at + h, self.dp[k], self.dp[k + 1]) } else { (at - h, at, self.dp[k - 1], self.dp[k]) };
        if !(da > 0.0 && db <= 0.0) {
            return (p, at);
        }
        let phi = a + (b - a) * da / (da - db);
        (self.closed(phi).max(p), phi)
    }

    /// Indicated work per cycle on the piston [J]: `integral (p - p_crankcase) * crown_area ds`
    /// over the 720 deg cycle (`s` the piston distance below TDC, so work is done
    /// on the piston while it moves down), by composite Simpson on 0.05 deg. The
    /// crankcase pressure does no net work over a cycle; it is kept so the
    /// integrand is the gas force the crank train sees.
    pub fn indicated_work(&self, crown_area: f64, p_crankcase: f64) -> f64 {
        let n = 14_400; // even: Simpson
        let h = 4.0 * PI / n as f64;
        let cyl = &self.params.cylinder;
        let f = |phi: f64| {
            let (_, dv) = cyl.volume(phi);
            let ds = dv / (PI / 4.0 * cyl.bore * cyl.bore);
            (self.pressure(phi) - p_crankcase) * crown_area * ds
        };
        let mut sum = f(-2.0 * PI) + f(2.0 * PI - 1e-12);
        for k in 1..n {
            let w = if k % 2 == 1 { 4.0 } else { 2.0 };
            sum += w * f(-2.0 * PI + k as f64 * h);
        }
        sum * h / 3.0
    }

    /// Mean indicated torque [N m]: the indicated work over the cycle's 4 pi of crank rotation.
    pub fn indicated_torque(&self, crown_area: f64, p_crankcase: f64) -> f64 {
        self.indicated_work(crown_area, p_crankcase) / (4.0 * PI)
    }
}

/// What the model is calibrated to: the peak pressure, where it occurs, and the
/// mean indicated torque (which sets the heat released, given the burn's phasing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationTargets {
    /// Peak cylinder pressure [Pa].
    pub peak_pressure: f64,
    /// Cycle angle of the peak [rad] after firing TDC.
    pub peak_angle: f64,
    /// Mean indicated torque [N m] on the piston crown area below.
    pub indicated_torque: f64,
    /// Crown area the gas force acts on [m^2].
    pub crown_area: f64,
    /// Crankcase pressure [Pa].
    pub p_crankcase: f64,
}

/// The calibration's result: the model and how far it is from each target.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The calibrated model.
    pub model: SingleZone,
    /// Relative residuals (peak pressure, peak angle in rad, indicated torque).
    pub residuals: [f64; 3],
    /// Newton iterations taken.
    pub iterations: usize,
}

/// Calibrate heat release, start of combustion and burn duration of `base` (the
/// Wiebe `a`, `m`, the cylinder and the gas-exchange data are kept) so that the
/// trace meets the three targets. Damped Newton on the three unknowns with a
/// forward-difference Jacobian, from `base` as the start; the residuals are the
/// relative errors of peak pressure and torque and the peak-angle error in rad.
/// Converged when all three are below 1e-9 (relative) / 1e-9 rad.
///
/// Hand-written: three smooth equations in three unknowns, where a generic
/// solver crate would add a dependency for 40 lines.
pub fn calibrate(base: &ModelParams, t: &CalibrationTargets) -> Result<Calibration, String> {
    let eval = |x: [f64; 3]| -> Option<([f64; 3], SingleZone)> {
        let [q, start, duration] = x;
        if !(q > 0.0 && duration > 0.0 && duration < 2.0 * PI && start > -PI && start < PI) {
            return None;
        }
        let mut p = base.clone();
        p.heat_release = q;
        p.wiebe.start = start;
        p.wiebe.duration = duration;
        let m = SingleZone::new(p);
        let (pk, at) = m.peak();
        let tq = m.indicated_torque(t.crown_area, t.p_crankcase);
        let r = [pk / t.peak_pressure - 1.0, at - t.peak_angle, tq / t.indicated_torque - 1.0];
        r.iter().all(|v| v.is_finite()).then_some((r, m))
    };
    let norm = |r: &[f64; 3]| r.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut x = [base.heat_release, base.wiebe.start, base.wiebe.duration];
    let (mut r, mut model) = eval(x).ok_or("the starting parameters give no valid trace")?;
    for it in 0..60 {
        if r.iter().all(|v| v.abs() < 1e-9) {
            return Ok(Calibration { model, residuals: r, iterations: it });
        }
        // Forward-difference Jacobian.
        let steps = [1e-6 * x[0], 1e-6, 1e-6];
        let mut jac = [[0.0; 3]; 3];
        for j in 0..3 {
            let mut xp = x;
            xp[j] += steps[j];
            let (rp, _) = eval(xp).ok_or("the calibration left the valid parameter range")?;
            for i in 0..3 {
                jac[i][j] = (rp[i] - r[i]) / steps[j];
            }
        }
        let dx = solve3(jac, [-r[0], -r[1], -r[2]]).ok_or("singular calibration Jacobian: the targets do not determine the parameters")?;
        // Damping: halve the step until the residual norm decreases.
        let mut lambda = 1.0;
        loop {
            let xn = [x[0] + lambda * dx[0], x[1] + lambda * dx[1], x[2] + lambda * dx[2]];
            if let Some((rn, mn)) = eval(xn) {
                if norm(&rn) < norm(&r) {
                    x = xn;
                    r = rn;
                    model = mn;
                    break;
                }
            }
            lambda *= 0.5;
            if lambda < 1e-4 {
                return Err(format!("the calibration stalled at residuals {r:?} (targets out of the model's reach?)"));
            }
        }
    }
    Err(format!("the calibration did not converge in 60 iterations (residuals {r:?})"))
}

/// Solve a 3x3 linear system by Cramer's rule (None if singular).
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if !(d.abs() > 0.0 && d.is_finite()) {
        return None;
    }
    let mut x = [0.0; 3];
    for (j, xj) in x.iter_mut().enumerate() {
        let mut m = a;
        for i in 0..3 {
            m[i][j] = b[i];
        }
        *xj = det(m) / d;
    }
    Some(x)
}

/// First-law pressure rate of the closed cycle: `dp/dphi` [Pa/rad].
pub fn closed_cycle_rate(params: &ModelParams, phi: f64, p: f64) -> f64 {
    let (v, dv) = params.cylinder.volume(phi);
    let g = params.gamma;
    (g - 1.0) / v * params.heat_release * params.wiebe.rate(phi) - g * p / v * dv
}

/// Cycle angle in [-2 pi, 2 pi) of an unwrapped crank angle with 0 at firing TDC.
pub fn cycle_angle(theta: f64) -> f64 {
    (theta + 2.0 * PI).rem_euclid(4.0 * PI) - 2.0 * PI
}

/// A measured pressure table: one or many whole cycles.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PressureTable {
    spline: Akima,
    /// First table angle [deg] and the span of the table [deg] (a multiple of 720).
    start_deg: f64,
    span_deg: f64,
}

/// A table refused: line (1-based) and reason.
#[derive(Debug, Clone, PartialEq)]
pub struct TableError {
    pub line: usize,
    pub reason: String,
}

impl PressureTable {
    /// Parse CSV text: lines `angle_deg, pressure_pa`; blank lines and lines
    /// starting with `#` are skipped; a first line that is not numeric is a
    /// header. At least 5 points, angles strictly increasing, pressures >= 0,
    /// the span from the first angle to the last a whole number of cycles
    /// (the last point closes the period, its pressure equal to the first
    /// within 1 %: the repeat must be continuous), or one sample short of it.
    pub fn parse(text: &str) -> Result<Self, TableError> {
        let mut xs: Vec<f64> = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        let mut last_line = 0;
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let t = raw.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            let cells: Vec<&str> = t.split([',', ';', '\t']).map(str::trim).collect();
            if cells.len() < 2 {
                return Err(TableError { line, reason: format!("expected two columns (angle in deg, pressure in Pa), found `{t}`") });
            }
            let a = cells[0].parse::<f64>();
            let p = cells[1].parse::<f64>();
            let (a, p) = match (a, p) {
                (Ok(a), Ok(p)) => (a, p),
                _ if xs.is_empty() && cells[0].parse::<f64>().is_err() && cells[1].parse::<f64>().is_err() => continue, // header
                (Err(_), _) => return Err(TableError { line, reason: format!("angle `{}` is not a number", cells[0]) }),
                (_, Err(_)) => return Err(TableError { line, reason: format!("pressure `{}` is not a number", cells[1]) }),
            };
            if !a.is_finite() || !p.is_finite() {
                return Err(TableError { line, reason: "value is not finite".into() });
            }
            if p < 0.0 {
                return Err(TableError { line, reason: format!("pressure {p} Pa is negative") });
            }
            if let Some(&prev) = xs.last() {
                if a <= prev {
                    return Err(TableError { line, reason: format!("angle {a} deg does not increase (previous {prev} deg)") });
                }
            }
            xs.push(a);
            ys.push(p);
            last_line = line;
        }
        if xs.len() < 5 {
            return Err(TableError { line: last_line.max(1), reason: format!("a pressure table needs at least 5 points, found {}", xs.len()) });
        }
        let span = xs[xs.len() - 1] - xs[0];
        let step = span / (xs.len() - 1) as f64;
        let cycles_closed = (span / CYCLE_DEG).round();
        let cycles_open = ((span + step) / CYCLE_DEG).round();
        if cycles_closed >= 1.0 && (span - cycles_closed * CYCLE_DEG).abs() < 1e-6 * CYCLE_DEG {
            // Closed: last point is the first of the next period.
            let (p0, pn) = (ys[0], ys[ys.len() - 1]);
            if (pn - p0).abs() > 0.01 * p0.abs().max(pn.abs()) {
                return Err(TableError {
                    line: last_line,
                    reason: format!("the table closes the period at {} deg but its pressure {pn} differs from the first {p0}", xs[xs.len() - 1]),
                });
            }
            let n = ys.len();
            ys[n - 1] = ys[0];
        } else if cycles_open >= 1.0 && (span + step - cycles_open * CYCLE_DEG).abs() < 0.05 * step {
            // Open: append the first point one period later.
            xs.push(xs[0] + cycles_open * CYCLE_DEG);
            ys.push(ys[0]);
        } else {
            return Err(TableError {
                line: last_line,
                reason: format!("the table spans {span} deg; it must cover whole 720 deg cycles (e.g. -360 to 360)"),
            });
        }
        let start_deg = xs[0];
        let span_deg = xs[xs.len() - 1] - xs[0];
        let spline = Akima::periodic(xs, ys).map_err(|reason| TableError { line: last_line, reason })?;
        Ok(PressureTable { spline, start_deg, span_deg })
    }

    /// Number of cycles in the table.
    pub fn cycles(&self) -> usize {
        (self.span_deg / CYCLE_DEG).round() as usize
    }

    /// Pressure at unwrapped crank angle `theta` [rad]: cycle k of the run
    /// plays table cycle k mod n.
    pub fn pressure(&self, theta: f64) -> f64 {
        let deg = theta.to_degrees();
        let a = self.start_deg + (deg - self.start_deg).rem_euclid(self.span_deg);
        self.spline.eval(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub fn e6() -> ModelParams {
        crate::default_model_params()
    }

    #[test]
    fn wiebe_fraction_at_known_angles() {
        // x_b(theta_s) = 0, x_b(theta_s + dtheta) = 1 - e^-a, and at the
        // middle 1 - exp(-a 0.5^(m+1)) (the Wiebe formula, Heywood eq. 9.23).
        let w = Wiebe { start: -0.3, duration: 0.8, a: 5.0, m: 2.0 };
        assert_eq!(w.fraction(-0.3), 0.0);
        assert!((w.fraction(0.5) - (1.0 - (-5.0f64).exp())).abs() < 1e-15);
        assert!((w.fraction(0.1) - (1.0 - (-5.0 * 0.125f64).exp())).abs() < 1e-15);
        // The rate is the derivative of the fraction (central difference).
        let h = 1e-6;
        assert!(((w.fraction(0.2 + h) - w.fraction(0.2 - h)) / (2.0 * h) - w.rate(0.2)).abs() < 1e-6);
    }

    #[test]
    fn motoring_compression_is_isentropic() {
        // With no heat release, p V^gamma is constant: at TDC p = p_ivc (V_ivc / V_c)^gamma
        // = p_intake * CR^gamma (V_ivc is the BDC volume).
        let mut p = e6();
        p.heat_release = 0.0;
        let m = SingleZone::new(p.clone());
        let expected = p.p_intake * p.cylinder.compression_ratio.powf(p.gamma);
        assert!((m.pressure(0.0) / expected - 1.0).abs() < 1e-6, "{} vs {expected}", m.pressure(0.0));
        // Back at BDC after expansion: the intake pressure again.
        assert!((m.pressure(PI) / p.p_intake - 1.0).abs() < 1e-6);
    }

    #[test]
    fn first_law_balance_over_the_closed_cycle() {
        // Q = Delta U + W with U = p V / (gamma - 1) and W = integral of p dV
        // (first law for an ideal gas with constant gamma, adiabatic walls).
        let p = e6();
        let m = SingleZone::new(p.clone());
        let (v0, _) = p.cylinder.volume(-PI);
        let (v1, _) = p.cylinder.volume(PI);
        let du = (m.pressure(PI) * v1 - m.pressure(-PI) * v0) / (p.gamma - 1.0);
        let n = 72_000;
        let mut work = 0.0;
        for k in 0..n {
            let a = -PI + 2.0 * PI * (k as f64 + 0.5) / n as f64;
            let (_, dv) = p.cylinder.volume(a);
            work += m.pressure(a) * dv * 2.0 * PI / n as f64;
        }
        let released = p.heat_release * (p.wiebe.fraction(PI) - p.wiebe.fraction(-PI));
        assert!(((du + work) / released - 1.0).abs() < 1e-4, "dU + W = {}, Q = {released}", du + work);
    }

    fn e6_targets() -> CalibrationTargets {
        CalibrationTargets {
            peak_pressure: e6_data::combustion::PEAK_PRESSURE,
            peak_angle: e6_data::combustion::PEAK_ANGLE,
            indicated_torque: e6_data::combustion::INDICATED_TORQUE,
            crown_area: e6_data::engine::CROWN_AREA,
            p_crankcase: e6_data::engine::P_CRANKCASE,
        }
    }

    #[test]
    fn e6_defaults_meet_the_calibration_targets() {
        // The defaults (e6_data::combustion) are the calibration's result, rounded to
        // 0.01 J / 0.01 deg: peak 35 bar at 12 deg (thesis Figs 5.7, 7.3) and the
        // indicated torque that holds 1800 rpm against the dynamometer.
        let m = SingleZone::new(e6());
        let (pk, at) = m.peak();
        let t = e6_targets();
        assert!((pk / t.peak_pressure - 1.0).abs() < 1e-3, "peak {pk}");
        assert!((at - t.peak_angle).abs() < 0.02f64.to_radians(), "at {} deg", at.to_degrees());
        let tq = m.indicated_torque(t.crown_area, t.p_crankcase);
        assert!((tq / t.indicated_torque - 1.0).abs() < 1e-3, "torque {tq}");
        // Re-running the calibration from the defaults converges at once to the same numbers.
        let c = calibrate(&e6(), &t).unwrap();
        let w = &c.model.params.wiebe;
        assert!((c.model.params.heat_release / e6().heat_release - 1.0).abs() < 1e-4);
        assert!((w.start - e6().wiebe.start).abs() < 0.01f64.to_radians());
        assert!((w.duration - e6().wiebe.duration).abs() < 0.01f64.to_radians());
    }

    #[test]
    fn calibration_recovers_the_parameters_that_made_the_targets() {
        // Round trip: a trace from known parameters (m = 2, Heywood's standard form)
        // gives targets; calibrating from a distant start recovers the parameters.
        let mut truth = e6();
        truth.wiebe.m = 2.0;
        truth.heat_release = 900.0;
        truth.wiebe.start = -20f64.to_radians();
        truth.wiebe.duration = 60f64.to_radians();
        let m = SingleZone::new(truth.clone());
        let (pk, at) = m.peak();
        let t = CalibrationTargets { peak_pressure: pk, peak_angle: at, indicated_torque: m.indicated_torque(4.3e-3, 1e5), crown_area: 4.3e-3, p_crankcase: 1e5 };
        let mut start = truth.clone();
        start.heat_release = 700.0;
        start.wiebe.start = -10f64.to_radians();
        start.wiebe.duration = 80f64.to_radians();
        let c = calibrate(&start, &t).unwrap();
        assert!((c.model.params.heat_release / 900.0 - 1.0).abs() < 1e-6, "{}", c.model.params.heat_release);
        assert!((c.model.params.wiebe.start - truth.wiebe.start).abs() < 1e-6);
        assert!((c.model.params.wiebe.duration - truth.wiebe.duration).abs() < 1e-6);
    }

    #[test]
    fn unreachable_targets_are_an_error_not_a_panic() {
        // 35 bar with 500 N m of indicated torque is beyond any heat release of this cylinder.
        let mut t = e6_targets();
        t.indicated_torque = 500.0;
        assert!(calibrate(&e6(), &t).is_err());
    }

    #[test]
    fn indicated_work_of_constant_volume_combustion_is_the_otto_cycle() {
        // Heat released in 4 deg about TDC (40 grid steps: the burn is resolved) with
        // equal intake and exhaust pressures and a near-instant blowdown: the closed cycle is Otto's, W = Q (1 - CR^(1 - gamma))
        // (any thermodynamics text), on the bore area; the gas force acts on the crown
        // area, so the work on the piston is that times crown / bore area.
        let mut p = e6();
        p.wiebe.start = -2f64.to_radians();
        p.wiebe.duration = 4f64.to_radians();
        p.wiebe.m = 2.0;
        p.heat_release = 600.0;
        p.p_exhaust = p.p_intake;
        p.blowdown = 0.01f64.to_radians();
        p.overlap = 0.01f64.to_radians();
        let m = SingleZone::new(p.clone());
        let bore_area = PI / 4.0 * p.cylinder.bore * p.cylinder.bore;
        let otto = 600.0 * (1.0 - p.cylinder.compression_ratio.powf(1.0 - p.gamma));
        let w = m.indicated_work(bore_area, 0.0);
        assert!((w / otto - 1.0).abs() < 2e-3, "W = {w} J, Otto {otto} J");
        // Crown area scales it; the crankcase pressure does no net work over a cycle.
        let w2 = m.indicated_work(4.3e-3, 1.01325e5);
        assert!((w2 / (w * 4.3e-3 / bore_area) - 1.0).abs() < 1e-9, "{w2}");
    }

    #[test]
    fn e6_calibration_peaks_near_35_bar_after_tdc() {
        // docs/model.md section 2 and thesis Figs 5.7/7.3: about 35 bar, 10-15 deg after firing TDC.
        let m = SingleZone::new(e6());
        let (pmax, at) = m.peak();
        assert!((33e5..=37e5).contains(&pmax), "peak {pmax}");
        assert!((10.0..=15.0).contains(&at.to_degrees()), "at {} deg", at.to_degrees());
        // Gas-exchange strokes near the intake / exhaust pressures.
        assert!((m.pressure(-1.5 * PI) - e6().p_intake).abs() < 1.0);
        assert!((m.pressure(1.5 * PI) - e6().p_exhaust).abs() < 1.0);
    }

    #[test]
    fn trace_is_continuous_over_the_whole_cycle() {
        let m = SingleZone::new(e6());
        let n = 72_000;
        let mut prev = m.pressure(-2.0 * PI);
        for k in 1..=n {
            let phi = -2.0 * PI + 4.0 * PI * k as f64 / n as f64;
            let p = m.pressure(cycle_angle(phi));
            assert!((p - prev).abs() < 2.5e4, "jump of {} Pa at {} deg", p - prev, phi.to_degrees());
            prev = p;
        }
    }

    #[test]
    fn cycle_angle_wraps_to_minus_360_plus_360() {
        assert!((cycle_angle(0.0)).abs() < 1e-15);
        assert!((cycle_angle(4.0 * PI + 0.1) - 0.1).abs() < 1e-12);
        assert!((cycle_angle(2.0 * PI) + 2.0 * PI).abs() < 1e-12);
        assert!((cycle_angle(-0.1) + 0.1).abs() < 1e-12);
    }

    fn table_text(cycles: usize, f: impl Fn(f64) -> f64) -> String {
        let mut s = String::from("angle_deg,pressure_pa\n");
        for k in 0..(cycles * 72) {
            let a = -360.0 + 10.0 * k as f64;
            s.push_str(&format!("{a},{}\n", f(a)));
        }
        s
    }

    #[test]
    fn table_reproduces_a_smooth_trace_and_repeats() {
        // A smooth periodic function sampled every 10 deg, played back by the
        // Akima spline: interpolation error well below 1 % of the amplitude.
        let f = |a: f64| 2e5 + 1e5 * (a.to_radians() / 2.0).cos();
        let t = PressureTable::parse(&table_text(1, f)).unwrap();
        assert_eq!(t.cycles(), 1);
        for a in [-355.0, -100.0, 3.3, 200.0, 359.0] {
            let th = (a as f64).to_radians();
            assert!((t.pressure(th) - f(a)).abs() < 1e3, "{a}: {} vs {}", t.pressure(th), f(a));
            assert!((t.pressure(th + 4.0 * PI) - t.pressure(th)).abs() < 1e-6);
        }
    }

    #[test]
    fn many_cycles_play_in_sequence() {
        // Two cycles with different peaks: cycle 0, 1, 0, 1 ...
        let f = |a: f64| if a < 360.0 { 1e5 + 1e5 * (a.to_radians() / 2.0).cos().max(0.0) } else { 1e5 + 2e5 * ((a - 720.0).to_radians() / 2.0).cos().max(0.0) };
        let t = PressureTable::parse(&table_text(2, f)).unwrap();
        assert_eq!(t.cycles(), 2);
        assert!((t.pressure(0.0) - 2e5).abs() < 1e3);
        assert!((t.pressure(4.0 * PI) - 3e5).abs() < 1e3);
        assert!((t.pressure(8.0 * PI) - 2e5).abs() < 1e3);
    }

    #[test]
    fn bad_tables_are_refused_with_line_and_reason() {
        let e = PressureTable::parse("a,p\n0,1e5\n10,1e5\n").unwrap_err();
        assert!(e.reason.contains("at least 5"), "{e:?}");
        let e = PressureTable::parse("0,1e5\n10,1e5\n5,1e5\n20,1\n30,1\n").unwrap_err();
        assert_eq!(e.line, 3);
        assert!(e.reason.contains("does not increase"));
        let e = PressureTable::parse("0,1e5\n10,abc\n").unwrap_err();
        assert_eq!((e.line, e.reason.contains("not a number")), (2, true));
        let e = PressureTable::parse("0,1e5\n10,1e5\n20,-3\n").unwrap_err();
        assert_eq!((e.line, e.reason.contains("negative")), (3, true));
        let e = PressureTable::parse("0,1\n10,1\n20,1\n30,1\n40,1\n").unwrap_err();
        assert!(e.reason.contains("whole 720"));
    }
}
