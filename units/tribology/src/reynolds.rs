//! 1-D Reynolds equation of a rigid parabolic line contact under sliding and
//! squeeze (docs/model.md section 6; thesis eqs 4.25-4.40; Martin 1916).
//!
//! Film `h(x) = h_m + x^2 / (2 R)`, no side leakage:
//!
//! `d/dx (h^3 dp/dx) = 6 eta u dh/dx + 12 eta dh_m/dt`
//!
//! with `u` the sliding speed of the one moving surface and `dh_m/dt` the squeeze
//! velocity (negative when the surfaces approach). `x` is the *flow coordinate*:
//! the lubricant is entrained towards `+x` (for `u < 0` the picture is mirrored;
//! the load does not depend on the sign of `u`). Boundary conditions: fully
//! flooded inlet `p(-inf) = 0`, Reynolds exit `p = dp/dx = 0` at the rupture
//! point `x_e`, cavitation (`p = 0`) beyond.
//!
//! First integral: `h^3 dp/dx = 6 eta u (h - h_e) + 12 eta hdot (x - x_e)`.
//!
//! **Analytic solution** (the thesis substitution `x = sqrt(2 R h_m) tan(gamma)`,
//! `h = h_m sec^2 gamma`, eqs 4.28-4.40), written with `phi = gamma + pi/2 in (0, pi)`:
//!
//! `p(phi) = 6 eta u sqrt(2 R h_m) / h_m^2 * [ I2(phi) - I4(phi)/sin^2(phi_e)
//!            + S ( -sin^4(phi)/4 + cot(phi_e) I4(phi) ) ]`,
//!
//! `I2 = int_0^phi sin^2`, `I4 = int_0^phi sin^4`, `S = 2 (hdot/u) sqrt(2R/h_m)`.
//! The rupture point solves `p(phi_e; phi_e) = 0` (eq. 4.40); multiplied by
//! `sin^2(phi_e)` and divided by `phi_e^5` it is
//!
//! `g(phi) = [sin^2 I2 - I4 - S (sin^6/4 - sin cos I4)] / phi^5`,
//!
//! which tends to `2/15 > 0` as `phi -> 0` and equals `-3 pi / (8 pi^5) < 0` at
//! `phi = pi`: a guaranteed bracket, solved by Brent's method ([`crate::roots`]).
//! The load per unit width (integrated by parts, closed form):
//!
//! `W' = 3 eta u R sin^2(phi_e) / h_m - 12 eta hdot (2R)^(3/2) h_m^(-3/2) K(phi_e)`,
//! `K = phi/8 - sin(4 phi)/32 - cos(phi) sin^3(phi)/4`.
//!
//! Checks: pure sliding gives `tan(gamma_e) = 0.4751` and Martin's
//! `W' = 2.448 eta u R / h_m`; pure approach (`u = 0`, `hdot < 0`) gives the
//! full-film `W' = 3 sqrt2 pi eta R^(3/2) (-hdot) / h_m^(3/2)`.
//! Peak pressure where `dp/dx = 0`: `tan(gamma_m) = -tan(gamma_e) - S`.
//!
//! [`solve_numerical`] integrates the same equation directly in `x` by
//! composite Gauss-Legendre quadrature with the rupture point found by a
//! bracketed root solve; the tests check the two against each other.
//!
//! Must never: panic, return a negative load, or a non-finite value for finite
//! input with `h_m > 0` (callers map films at or below zero to a positive
//! effective film, see [`effective_film`]).

use crate::quadrature::gl16;
use crate::lazy_grid::LazyGrid;
use crate::roots::brent;
use std::f64::consts::PI;

/// `x - sin(x)` without cancellation for small `x`.
pub fn x_minus_sin(x: f64) -> f64 {
    if x.abs() < 1.0 {
        // x^3/3! - x^5/5! + ...
        let x2 = x * x;
        let mut term = x * x2 / 6.0;
        let mut sum = term;
        let mut k = 3.0;
        while term.abs() > 1e-18 * sum.abs() {
            term *= -x2 / ((2.0 * k - 2.0) * (2.0 * k - 1.0));
            sum += term;
            k += 1.0;
            if k > 40.0 {
                break;
            }
        }
        sum
    } else {
        x - x.sin()
    }
}

/// `I2(phi) = int_0^phi sin^2 t dt = (2 phi - sin 2phi)/4`.
pub fn i2(phi: f64) -> f64 {
    x_minus_sin(2.0 * phi) / 4.0
}

/// `I4(phi) = int_0^phi sin^4 t dt = 3phi/8 - sin(2phi)/4 + sin(4phi)/32`, by its
/// Maclaurin series for `phi < 0.5` (the closed form cancels to `phi^5/5` there).
pub fn i4(phi: f64) -> f64 {
    if phi < 0.5 {
        // sin^4 t = sum_{k>=2} (-1)^k (4^(2k) - 4^(k+1)) / (8 (2k)!) t^(2k)
        let mut sum = 0.0;
        let mut fact = 24.0; // (2k)! for k = 2
        let mut p = phi.powi(5); // phi^(2k+1)
        let phi2 = phi * phi;
        for k in 2..30 {
            let kf = k as f64;
            let c = (16f64.powi(k) - 4f64.powi(k + 1)) / (8.0 * fact);
            let term = if k % 2 == 0 { c } else { -c } * p / (2.0 * kf + 1.0);
            sum += term;
            if term.abs() < 1e-18 * sum.abs() {
                break;
            }
            fact *= (2.0 * kf + 1.0) * (2.0 * kf + 2.0);
            p *= phi2;
        }
        sum
    } else {
        3.0 * phi / 8.0 - (2.0 * phi).sin() / 4.0 + (4.0 * phi).sin() / 32.0
    }
}

/// `K(phi) = int_0^phi sin^2 cos^2 - cos(phi) sin^3(phi) / 4`.
pub fn k_fun(phi: f64) -> f64 {
    x_minus_sin(4.0 * phi) / 32.0 - phi.cos() * phi.sin().powi(3) / 4.0
}

/// `sin`, `cos`, `I2`, `I4` and `K` at one angle `phi` (see [`phi_trig`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct PhiTrig {
    pub sin: f64,
    pub cos: f64,
    pub i2: f64,
    pub i4: f64,
    pub k: f64,
}

/// [`i2`], [`i4`], [`k_fun`] (and `sin`, `cos`) of `phi` from one `sin_cos`:
/// `sin 2phi = 2 sin cos`, `cos 2phi = (cos - sin)(cos + sin)`, `sin 4phi =
/// 2 sin 2phi cos 2phi` instead of three more sines (the same closed forms and
/// the same series where they cancel; equal to the separate functions to a
/// few ulps of their largest term, tested). The hot path of [`LineContact::solve`]
/// and of the load partials the skirt's Jacobian needs.
pub fn phi_trig(phi: f64) -> PhiTrig {
    let (sn, cs) = phi.sin_cos();
    let s2 = 2.0 * sn * cs;
    let c2 = (cs - sn) * (cs + sn);
    let s4 = 2.0 * s2 * c2;
    // x - sin x by its series below 1 (x_minus_sin's own switch), else by the identity's sine.
    let x_minus = |x: f64, sin_x: f64| if x.abs() < 1.0 { x_minus_sin(x) } else { x - sin_x };
    let i4v = if phi < 0.5 { i4(phi) } else { 3.0 * phi / 8.0 - s2 / 4.0 + s4 / 32.0 };
    PhiTrig { sin: sn, cos: cs, i2: x_minus(2.0 * phi, s2) / 4.0, i4: i4v, k: x_minus(4.0 * phi, s4) / 32.0 - cs * sn * sn * sn / 4.0 }
}

/// `N(phi, S) = phi^5 g(phi)` (the rupture function of the module docs before
/// the scaling) and `dN/dphi = 2 sin cos I2 - S (sin^5 cos / 2 - cos(2 phi) I4)`
/// (the `sin^4` terms of `d(sin^2 I2)` and `dI4` cancel).
fn rupture_n(phi: f64, s: f64) -> (f64, f64) {
    let t = phi_trig(phi);
    let (sn, cs) = (t.sin, t.cos);
    let sn2 = sn * sn;
    let sn4 = sn2 * sn2;
    let n = sn2 * t.i2 - t.i4 - s * (sn4 * sn2 / 4.0 - sn * cs * t.i4);
    let dn = 2.0 * sn * cs * t.i2 - s * (0.5 * sn4 * sn * cs - (cs - sn) * (cs + sn) * t.i4);
    (n, dn)
}

/// Rupture function `g(phi)` of the module docs (scaled by `phi^-5`).
fn rupture_fn(phi: f64, s: f64) -> f64 {
    let (sn, cs) = phi.sin_cos();
    let i4v = i4(phi);
    (sn * sn * i2(phi) - i4v - s * (sn.powi(6) / 4.0 - sn * cs * i4v)) / phi.powi(5)
}

/// The rupture angle by Brent's method on the guaranteed bracket (module docs),
/// to 1e-14 rad: the reference method, used to build [`RuptureTable`] and
/// wherever its Newton step is refused.
pub fn rupture_angle_brent(s: f64) -> f64 {
    rupture_brent(s).0
}

/// The rupture angle `phi_e(S)` as a function of the squeeze number alone
/// (`|S| < S_LIMIT`): a cubic Hermite table in `t = asinh(S)` (step 0.02 on
/// `[-24, 24]`, node values by [`rupture_angle_brent`], node slopes exact by the
/// implicit function theorem `dphi_e/dS = -N_S / N_phi`) gives a start within
/// about 1e-9 of the root; one Newton step on `N(phi, S)` from there squares
/// that error (to round-off). A pure function of `S`, whatever was solved before.
/// The nodes are computed by chunk when first read ([`LazyGrid`]: a Brent solve
/// each; a run pays for the squeeze numbers it reaches, with the values of the
/// whole build bit for bit).
struct RuptureTable {
    t0: f64,
    dt: f64,
    /// Node `k` at `t = t0 + dt k`: `[phi_e, dphi_e/dt]`.
    nodes: LazyGrid<2>,
}

const RUPTURE_T_MAX: f64 = 24.0;
const RUPTURE_DT: f64 = 0.02;

/// Node `k` of the rupture table, at `t = -RUPTURE_T_MAX + RUPTURE_DT k` (the squeeze
/// number `S = sinh t`): `[phi_e, dphi_e/dt]`, the root by Brent's method and its slope
/// by the implicit function theorem.
fn rupture_node(k: usize) -> [f64; 2] {
    let t = -RUPTURE_T_MAX + RUPTURE_DT * k as f64;
    let s = t.sinh();
    let p = rupture_angle_brent(s);
    // dN/dS = -(sin^6/4 - sin cos I4); dS/dt = cosh t.
    let tr = phi_trig(p);
    let n_s = -(tr.sin.powi(6) / 4.0 - tr.sin * tr.cos * tr.i4);
    let (_, n_phi) = rupture_n(p, s);
    [p, if n_phi != 0.0 { -n_s / n_phi * t.cosh() } else { 0.0 }]
}

impl RuptureTable {
    fn build() -> RuptureTable {
        let n = (2.0 * RUPTURE_T_MAX / RUPTURE_DT).round() as usize;
        let nodes = LazyGrid::new(n + 1, rupture_node);
        RuptureTable { t0: -RUPTURE_T_MAX, dt: RUPTURE_DT, nodes }
    }

    /// The table's start value at `S` (`None` outside the table).
    fn guess(&self, s: f64) -> Option<f64> {
        // asinh as ln(|S| + sqrt(S^2 + 1)): locating the cell needs no more accuracy.
        let a = s.abs();
        let y = (a + (a * a + 1.0).sqrt()).ln();
        let t = if s < 0.0 { -y } else { y };
        let x = (t - self.t0) / self.dt;
        if !(x >= 0.0 && x < (self.nodes.len() - 1) as f64) {
            return None;
        }
        let i = x as usize; // x >= 0: truncation is floor
        let u = x - i as f64;
        let ([y0, d0], [y1, d1]) = self.nodes.get_pair(i);
        let (m0, m1) = (d0 * self.dt, d1 * self.dt);
        let u2 = u * u;
        let u3 = u2 * u;
        Some((2.0 * u3 - 3.0 * u2 + 1.0) * y0 + (u3 - 2.0 * u2 + u) * m0 + (-2.0 * u3 + 3.0 * u2) * y1 + (u3 - u2) * m1)
    }
}

fn rupture_table() -> &'static RuptureTable {
    static T: std::sync::OnceLock<RuptureTable> = std::sync::OnceLock::new();
    T.get_or_init(RuptureTable::build)
}

/// The rupture angle `phi_e(S)` for `|S| < S_LIMIT`: the tabulated start and one
/// Newton step ([`RuptureTable`]); [`rupture_angle_brent`] if the step is not
/// tiny (more than 1e-7 of the angle: never seen, a safety net) or leaves `(0, pi)`.
/// Agrees with the Brent solve to its 1e-14 tolerance (tested over `S` from
/// -1e10 to 1e10 between the nodes).
pub fn rupture_angle(s: f64) -> f64 {
    rupture_solve(s).0
}

/// [`rupture_angle`] and its iteration count (1: the Newton step; else Brent's).
fn rupture_solve(s: f64) -> (f64, u32) {
    if let Some(p0) = rupture_table().guess(s) {
        let (n, dn) = rupture_n(p0, s);
        let step = n / dn;
        let p1 = p0 - step;
        if step.abs() <= 1e-7 * p0 && p1 > 0.0 && p1 < PI {
            return (p1, 1);
        }
    }
    rupture_brent(s)
}

/// [`rupture_angle_brent`] and its iteration count.
fn rupture_brent(s: f64) -> (f64, u32) {
    let phi_lo = (0.1 / s.abs().max(1.0)).min(1e-3);
    match brent(|phi| rupture_fn(phi, s), phi_lo, PI, 1e-14) {
        Ok(r) => (r.x, r.iterations),
        // Cannot happen (g > 0 at phi_lo, g < 0 at pi by construction); documented fallback: Martin.
        Err(_) => (PI / 2.0 + 0.4751_f64.atan(), 0),
    }
}

/// Dimensionless pressure `P(phi; phi_e)` (module docs).
fn pressure_dimless(phi: f64, phi_e: f64, s: f64) -> f64 {
    let (se, ce) = phi_e.sin_cos();
    let i4v = i4(phi);
    i2(phi) - i4v / (se * se) + s * (-phi.sin().powi(4) / 4.0 + ce / se * i4v)
}

/// [`pressure_dimless`] from the trigonometry of `phi` and `sin`, `cos` of `phi_e`.
fn pressure_dimless_trig(t: &PhiTrig, se: f64, ce: f64, s: f64) -> f64 {
    let sn2 = t.sin * t.sin;
    t.i2 - t.i4 / (se * se) + s * (-sn2 * sn2 / 4.0 + ce / se * t.i4)
}

/// Beyond this `|S|` the squeeze dominates completely (rupture at the inlet for
/// separation, no rupture for approach).
pub const S_LIMIT: f64 = 1e10;

/// A smooth film bounded below by `h_floor`, for the hydrodynamic solution:
/// `h_eff = h_floor + s ln(1 + exp((h - h_floor)/s))` with `s = h_floor/2`
/// (a shifted softplus). `h_eff = h` to within `s e^(-40)` once `h > h_floor + 40 s`
/// (21 h_floor), `h_eff -> h_floor` for `h -> -inf` (interference): the
/// hydrodynamic load stays bounded while the asperity load (true `h`) grows.
pub fn effective_film(h: f64, h_floor: f64) -> f64 {
    let sc = 0.5 * h_floor;
    let z = (h - h_floor) / sc;
    if z > 40.0 {
        h
    } else {
        h_floor + sc * z.exp().ln_1p()
    }
}

/// `d h_eff / d h` of [`effective_film`] (a logistic function, in (0, 1]).
pub fn effective_film_slope(h: f64, h_floor: f64) -> f64 {
    let z = ((h - h_floor) / (0.5 * h_floor)).clamp(-700.0, 700.0);
    if z > 40.0 {
        1.0
    } else {
        1.0 / (1.0 + (-z).exp())
    }
}

/// A rigid parabolic line contact.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LineContact {
    /// Profile radius R \[m\].
    pub radius: f64,
}

/// Solution of the line-contact problem (per unit width).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LineContactSolution {
    /// Load per unit width W' \[N/m\] (>= 0).
    pub load_per_width: f64,
    /// Peak pressure \[Pa\].
    pub p_max: f64,
    /// Rupture point in `phi = gamma + pi/2` (`pi` = full film, no rupture).
    pub phi_e: f64,
    /// Rupture point in the flow coordinate \[m\], measured from the minimum film
    /// (capped at `+-1e6 sqrt(2 R h_m)` for a full film / rupture at the inlet).
    pub x_rupture: f64,
    /// Film at the rupture point `h_e = h_m / sin^2(phi_e)` \[m\].
    pub h_rupture: f64,
    /// Squeeze number `S = 2 (hdot/|u|) sqrt(2R/h_m)` (+-inf for u = 0).
    pub squeeze_number: f64,
    /// Iterations of the rupture root solve.
    pub iterations: u32,
    /// Minimum film used \[m\].
    pub h_m: f64,
    /// `sqrt(2 R h_m)` \[m\], the length scale of the contact.
    pub length_scale: f64,
    /// Sliding speed magnitude \[m/s\] and viscosity \[Pa s\] used.
    pub speed: f64,
    pub viscosity: f64,
    pub squeeze_velocity: f64,
    /// [`phi_trig`] of `phi_e` where the rupture was solved (sliding with
    /// `|S| < S_LIMIT`); all zero in the pure-approach, separation and
    /// degenerate cases. Kept so that derivatives at this solution need no
    /// second `sin_cos` (bit-identical to `phi_trig(phi_e)`).
    pub trig_e: PhiTrig,
}

impl LineContactSolution {
    /// `tan(gamma_e) = x_e / sqrt(2 R h_m)`.
    pub fn tan_gamma_e(&self) -> f64 {
        -1.0 / (self.phi_e.tan())
    }

    /// Pressure \[Pa\] at flow coordinate `x` \[m\].
    pub fn pressure(&self, x: f64) -> f64 {
        if self.load_per_width <= 0.0 || x >= self.x_rupture {
            return 0.0;
        }
        let a = self.length_scale;
        let phi = (x / a).atan() + PI / 2.0;
        let h = self.h_m;
        if self.speed == 0.0 || !self.squeeze_number.is_finite() {
            // Pure squeeze, full film: h^3 p' = 12 eta hdot x -> p = -3 eta hdot (2R) ... closed form
            // p(phi) = 12 eta hdot (2R) / h^2 * (-sin^4(phi)/4 + 1/4 ... ) evaluated from J:
            // p = 24 eta hdot R / h^2 * (-(sin^4 phi)/4)
            let r = a * a / (2.0 * h);
            return (24.0 * self.viscosity * self.squeeze_velocity * r / (h * h) * (-(phi.sin().powi(4)) / 4.0)).max(0.0);
        }
        let scale = 6.0 * self.viscosity * self.speed * a / (h * h);
        (scale * pressure_dimless(phi, self.phi_e, self.squeeze_number)).max(0.0)
    }
}

impl LineContact {
    /// Analytic solution for viscosity `eta` \[Pa s\], sliding speed `u` \[m/s\] (either
    /// sign), minimum film `h_m` \[m\] (> 0) and squeeze velocity `dh_dt` \[m/s\].
    /// A non-positive or non-finite film returns the zero solution.
    pub fn solve(&self, eta: f64, u: f64, h_m: f64, dh_dt: f64) -> LineContactSolution {
        let mut sol = LineContactSolution { phi_e: PI, h_m, speed: u.abs(), viscosity: eta, squeeze_velocity: dh_dt, ..Default::default() };
        if !(h_m > 0.0) || !(eta > 0.0) || !u.is_finite() || !dh_dt.is_finite() || !(self.radius > 0.0) {
            return sol;
        }
        let r = self.radius;
        let uu = u.abs();
        let a = (2.0 * r * h_m).sqrt();
        sol.length_scale = a;
        sol.h_rupture = h_m;
        let s = if uu > 0.0 { 2.0 * dh_dt / uu * (2.0 * r / h_m).sqrt() } else { f64::INFINITY * dh_dt.signum() };
        sol.squeeze_number = if uu > 0.0 { s } else if dh_dt == 0.0 { 0.0 } else { s };
        // (2R/h_m)^(3/2) as q sqrt(q): the sqrt the squeeze number takes, no powf.
        let q = 2.0 * r / h_m;
        let squeeze_full = -12.0 * eta * dh_dt * (q * q.sqrt());
        if uu == 0.0 || s <= -S_LIMIT || s >= S_LIMIT || s.is_nan() {
            if dh_dt < 0.0 && !(s >= S_LIMIT) {
                // Full-film pure approach: W' = -12 eta hdot (2R)^1.5 h^-1.5 pi/8, p_max = -6 eta hdot R / h^2.
                sol.load_per_width = squeeze_full * PI / 8.0;
                sol.p_max = -6.0 * eta * dh_dt * r / (h_m * h_m);
                sol.x_rupture = 1e6 * a;
                sol.h_rupture = h_m * 1e12;
                sol.squeeze_number = f64::NEG_INFINITY;
            } else {
                // Separation (or rest): the film cavitates, no load.
                sol.phi_e = 0.0;
                sol.x_rupture = -1e6 * a;
            }
            return sol;
        }
        let (phi_e, iters) = rupture_solve(s);
        sol.phi_e = phi_e;
        sol.iterations = iters;
        let te = phi_trig(phi_e);
        sol.trig_e = te;
        let (se, ce) = (te.sin, te.cos);
        let w = 3.0 * eta * uu * r * se * se / h_m + squeeze_full * te.k;
        sol.load_per_width = w.max(0.0);
        sol.x_rupture = (-a * ce / se).clamp(-1e6 * a, 1e6 * a);
        sol.h_rupture = h_m / (se * se).max(1e-12);
        // Peak pressure: tan(gamma_m) = cot(phi_e) - S.
        let phi_m = ((ce / se) - s).atan() + PI / 2.0;
        let scale = 6.0 * eta * uu * a / (h_m * h_m);
        let p_dimless = if phi_m < phi_e { pressure_dimless_trig(&phi_trig(phi_m), se, ce, s) } else { pressure_dimless_trig(&te, se, ce, s) };
        sol.p_max = (scale * p_dimless).max(0.0);
        sol
    }

    /// d(load per width)/d(h_m) and d/d(dh_dt) by central differences of the
    /// analytic solution (steps relative to the film and to the squeeze scale).
    pub fn load_derivatives(&self, eta: f64, u: f64, h_m: f64, dh_dt: f64) -> (f64, f64) {
        let dh = 1e-6 * h_m;
        let dv = 1e-6 * (dh_dt.abs() + 1e-3 * u.abs() * (h_m / self.radius).sqrt() + 1e-9);
        let w = |h: f64, v: f64| self.solve(eta, u, h, v).load_per_width;
        ((w(h_m + dh, dh_dt) - w(h_m - dh, dh_dt)) / (2.0 * dh), (w(h_m, dh_dt + dv) - w(h_m, dh_dt - dv)) / (2.0 * dv))
    }
}

/// Result of the direct numerical integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NumericalSolution {
    pub load_per_width: f64,
    pub x_rupture: f64,
}

/// Composite Gauss-Legendre integral of `f` over `[-X_inf, x_end]`, with
/// geometric panels on the long inlet (`X_inf = 2^12 a`) and panels of `a/8` near the contact.
fn integrate_inlet<F: Fn(f64) -> f64>(f: F, a: f64, x_end: f64) -> f64 {
    let (xg, wg) = gl16();
    let seg = |lo: f64, hi: f64| -> f64 {
        if hi <= lo {
            return 0.0;
        }
        let (m, hh) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        (0..xg.len()).map(|k| wg[k] * hh * f(m + hh * xg[k])).sum::<f64>()
    };
    let mut total = 0.0;
    let split = (-2.0 * a).min(x_end);
    let mut hi = -2.0 * a;
    for k in 1..=12 {
        let lo = -2.0 * a * 2f64.powi(k);
        total += seg(lo, hi.min(split));
        hi = lo;
    }
    if x_end > split {
        let n = (((x_end - split) / (a / 8.0)).ceil() as usize).clamp(1, 4000);
        let d = (x_end - split) / n as f64;
        for i in 0..n {
            total += seg(split + d * i as f64, split + d * (i + 1) as f64);
        }
    }
    total
}

/// Direct numerical solution of the same problem in the physical coordinate `x`
/// (no substitution, no closed-form integrals): `p(x_e) = int f dx` with
/// `f = [6 eta u (h - h_e) + 12 eta hdot (x - x_e)] / h^3` from a distant inlet,
/// rupture `x_e` by Brent's method on a bracket found by scanning from the inlet
/// side for the first sign change, and the load `W' = int p dx = int (x_e - x) f(x) dx`
/// (Fubini on the double integral). For checking the analytic solution; slow.
pub fn solve_numerical(radius: f64, eta: f64, u: f64, h_m: f64, dh_dt: f64) -> Option<NumericalSolution> {
    let uu = u.abs();
    let a = (2.0 * radius * h_m).sqrt();
    let h = |x: f64| h_m + x * x / (2.0 * radius);
    let f = move |x: f64, xe: f64| (6.0 * eta * uu * (h(x) - h(xe)) + 12.0 * eta * dh_dt * (x - xe)) / h(x).powi(3);
    let exit = |xe: f64| integrate_inlet(|x| f(x, xe), a, xe);
    // Scan for the first + -> - change of p(x_e; x_e).
    let mut x0 = -3.0 * a;
    let mut e0 = exit(x0);
    let mut bracket = None;
    for i in 1..=400 {
        let x1 = -3.0 * a + 0.1 * a * i as f64;
        let e1 = exit(x1);
        if e0 > 0.0 && e1 <= 0.0 {
            bracket = Some((x0, x1));
            break;
        }
        x0 = x1;
        e0 = e1;
    }
    let (lo, hi) = bracket?;
    let xe = brent(exit, lo, hi, 1e-12 * a).ok()?.x;
    let w = integrate_inlet(|x| (xe - x) * f(x, xe), a, xe);
    Some(NumericalSolution { load_per_width: w, x_rupture: xe })
}

/// Pressure at `x` from the numerical integration for a given rupture point.
pub fn pressure_numerical(radius: f64, eta: f64, u: f64, h_m: f64, dh_dt: f64, x_rupture: f64, x: f64) -> f64 {
    let uu = u.abs();
    let a = (2.0 * radius * h_m).sqrt();
    let h = |x: f64| h_m + x * x / (2.0 * radius);
    let he = h(x_rupture);
    integrate_inlet(|t| (6.0 * eta * uu * (h(t) - he) + 12.0 * eta * dh_dt * (t - x_rupture)) / h(t).powi(3), a, x)
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 0.5;
    const ETA: f64 = 0.01;

    #[test]
    fn pure_sliding_gives_martins_load() {
        // Martin (1916), rigid cylinder, Reynolds exit: W' = 2.448 eta u R / h
        // (docs/model.md section 6). The coefficient is quoted to 4 digits
        // (3 cos^2(atan 0.47513) = 2.44748 exactly), hence the 3e-4 tolerance.
        for &(u, h) in &[(10.0, 10e-6), (0.3, 1e-6), (-5.0, 40e-6)] {
            let s = LineContact { radius: R }.solve(ETA, u, h, 0.0);
            let want = 2.448 * ETA * u.abs() * R / h;
            assert!(((s.load_per_width - want) / want).abs() < 3e-4, "{} vs {want}", s.load_per_width);
        }
    }

    #[test]
    fn solution_carries_the_trigonometry_of_its_rupture_angle() {
        // The derivatives reuse trig_e instead of recomputing it: it must be
        // phi_trig(phi_e) bit for bit wherever a rupture was solved, and Martin's
        // angle for pure sliding (phi_e = pi/2 + atan 0.47513, Martin 1916).
        let c = LineContact { radius: R };
        for &(u, h, v) in &[(10.0, 10e-6, 0.0), (-6.0, 4e-6, 3e-3), (0.05, 8e-6, -0.02), (9.0, 1e-7, -1e-4)] {
            let s = c.solve(ETA, u, h, v);
            assert!(s.squeeze_number.abs() < S_LIMIT);
            assert_eq!(s.trig_e, phi_trig(s.phi_e), "u {u} h {h} v {v}");
        }
        let martin = c.solve(ETA, 10.0, 10e-6, 0.0);
        assert!((martin.trig_e.cos / martin.trig_e.sin + 0.47513).abs() < 1e-4);
        // Pure approach and separation solve no rupture: nothing carried.
        assert_eq!(c.solve(ETA, 0.0, 5e-6, -1e-3).trig_e, PhiTrig::default());
        assert_eq!(c.solve(ETA, 0.0, 5e-6, 1e-3).trig_e, PhiTrig::default());
    }

    #[test]
    fn pure_sliding_rupture_point_is_tan_chi_0_475() {
        // Martin: x_e / sqrt(2 R h) = tan(chi) = 0.4751 (thesis eq. 4.40 root).
        let s = LineContact { radius: R }.solve(ETA, 10.0, 10e-6, 0.0);
        assert!((s.tan_gamma_e() - 0.4751).abs() < 2e-4, "{}", s.tan_gamma_e());
        assert!((s.x_rupture / s.length_scale - 0.4751).abs() < 2e-4);
        // Peak pressure at x = -x_e (symmetry of the first integral for S = 0).
        let pm = s.pressure(-s.x_rupture);
        assert!(((pm - s.p_max) / pm).abs() < 1e-10);
    }

    #[test]
    fn pure_squeeze_matches_the_closed_form() {
        // Rigid cylinder approaching a plane, full film (Hamrock ch. 14):
        // W' = 3 sqrt(2) pi eta R^1.5 (-hdot) / h^1.5, p_max = 6 eta R (-hdot) / h^2.
        let (h, v) = (5e-6, -1e-3);
        let s = LineContact { radius: R }.solve(ETA, 0.0, h, v);
        let want = 3.0 * 2f64.sqrt() * PI * ETA * R.powf(1.5) * (-v) / h.powf(1.5);
        assert!(((s.load_per_width - want) / want).abs() < 1e-12, "{} vs {want}", s.load_per_width);
        assert!(((s.p_max - 6.0 * ETA * R * (-v) / (h * h)) / s.p_max).abs() < 1e-12);
        // The sliding solution tends to it as the squeeze dominates (u -> 0).
        let s2 = LineContact { radius: R }.solve(ETA, 1e-7, h, v);
        assert!(((s2.load_per_width - want) / want).abs() < 1e-4, "{}", s2.load_per_width);
        // Separating squeeze alone carries nothing.
        assert_eq!(LineContact { radius: R }.solve(ETA, 0.0, h, 1e-3).load_per_width, 0.0);
    }

    #[test]
    fn analytic_and_numerical_integration_agree() {
        // Independent method: direct quadrature in x with its own rupture search.
        let c = LineContact { radius: R };
        for &(u, h, v) in &[(10.0, 10e-6, 0.0), (10.0, 10e-6, -2e-3), (10.0, 10e-6, 2e-3), (2.0, 3e-6, -5e-4), (5.0, 20e-6, 0.01)] {
            let a = c.solve(ETA, u, h, v);
            let n = solve_numerical(R, ETA, u, h, v).expect("numerical bracket");
            assert!(((a.load_per_width - n.load_per_width) / a.load_per_width).abs() < 1e-6, "u {u} v {v}: {} vs {}", a.load_per_width, n.load_per_width);
            assert!((a.x_rupture - n.x_rupture).abs() < 1e-6 * a.length_scale, "{} vs {}", a.x_rupture, n.x_rupture);
            for &xf in &[-2.0, -0.5, 0.0, 0.3] {
                let x = xf * a.length_scale;
                if x < a.x_rupture {
                    let pa = a.pressure(x);
                    let pn = pressure_numerical(R, ETA, u, h, v, n.x_rupture, x);
                    assert!((pa - pn).abs() < 1e-6 * a.p_max, "p({xf}): {pa} vs {pn}");
                }
            }
        }
    }

    /// The reference root of the accuracy tests: Brent on the same bracket
    /// converged to round-off (`xtol = 0`: the bracket closes to a few ulps).
    fn rupture_tight(s: f64) -> f64 {
        let phi_lo = (0.1 / s.abs().max(1.0)).min(1e-3);
        brent(|phi| rupture_fn(phi, s), phi_lo, PI, 0.0).unwrap().x
    }

    #[test]
    fn lazy_rupture_table_nodes_are_brent_roots_and_fill_only_where_read() {
        // Reference: rupture_angle_brent at the node's squeeze number S = sinh(-24 + 0.02 k)
        // (the definition of node k), and the implicit-function slope from rupture_n.
        let table = RuptureTable::build();
        assert_eq!(table.nodes.chunks_filled(), 0, "nothing is computed before the first read");
        let s = 0.3;
        let guess = table.guess(s).unwrap();
        assert_eq!(table.nodes.chunks_filled(), 1, "S = 0.3 (t = 0.2955) needs nodes 1214 and 1215 (chunk 37)");
        assert!((guess - rupture_tight(s)).abs() < 1e-8, "the start value is within the table's 1e-9 of the root");
        for k in [0, 31, 32, 1200, 1214, 1215, 2400] {
            // node k is its function at k, wherever its chunk lies
            assert_eq!(table.nodes.get(k).map(f64::to_bits), rupture_node(k).map(f64::to_bits), "node {k}");
            let sk = (-RUPTURE_T_MAX + RUPTURE_DT * k as f64).sinh();
            assert_eq!(rupture_node(k)[0].to_bits(), rupture_angle_brent(sk).to_bits(), "node {k} is the Brent root at S = {sk}");
        }
    }

    #[test]
    fn tabulated_rupture_angle_with_one_newton_step_is_the_root() {
        // Reference: Brent converged to round-off on g, at squeeze numbers between
        // the table nodes from -1e10 to 1e10 (both signs, every decade) and at 0.
        let table = rupture_table();
        let mut worst_guess: f64 = 0.0;
        let mut worst: f64 = 0.0;
        let mut check = |s: f64| {
            let want = rupture_tight(s);
            let (got, iters) = rupture_solve(s);
            assert_eq!(iters, 1, "S = {s}: the Newton step was refused");
            let guess = table.guess(s).unwrap();
            worst_guess = worst_guess.max(((guess - want) / want).abs());
            let err = ((got - want) / want).abs();
            worst = worst.max(err);
            assert!(err <= 1e-14, "S = {s}: {got} vs {want} ({err:e})");
            // And the production Brent (absolute tolerance 1e-14) agrees to that tolerance.
            assert!((got - rupture_angle_brent(s)).abs() <= 1e-14, "S = {s}");
        };
        check(0.0);
        for e in -12..=10 {
            for m in [1.0, 1.37, 2.0, 3.3, 5.1, 7.77] {
                let s = m * 10f64.powi(e);
                if s < S_LIMIT {
                    check(s);
                    check(-s);
                }
            }
        }
        for k in 0..2000 {
            // Dense in the middle of the table, off the nodes.
            let t = -12.0 + 24.0 * (k as f64 + 0.377) / 2000.0;
            check(t.sinh());
        }
        eprintln!("rupture angle: table start within {worst_guess:e}, after the Newton step {worst:e} (relative)");
        assert!(worst_guess < 1e-8, "{worst_guess:e}");
    }

    #[test]
    fn one_sin_cos_trigonometry_is_the_separate_functions() {
        // Reference: i2, i4, k_fun (sin of 2 phi and 4 phi, series where they cancel) and sin_cos.
        for k in 0..=4000 {
            let phi = 1e-6 + (PI - 2e-6) * k as f64 / 4000.0;
            let t = phi_trig(phi);
            let (sn, cs) = phi.sin_cos();
            assert_eq!((t.sin, t.cos), (sn, cs));
            // The closed forms subtract terms of size phi (3 phi / 8, 2 phi): a few ulps of those.
            let tol = 8.0 * f64::EPSILON * phi;
            assert!((t.i2 - i2(phi)).abs() <= tol, "I2({phi}): {} vs {}", t.i2, i2(phi));
            assert!((t.i4 - i4(phi)).abs() <= tol, "I4({phi}): {} vs {}", t.i4, i4(phi));
            assert!((t.k - k_fun(phi)).abs() <= tol, "K({phi}): {} vs {}", t.k, k_fun(phi));
        }
    }

    #[test]
    fn rupture_slope_is_the_derivative_of_n() {
        // Reference: central differences of N = phi^5 g(phi) (rupture_fn) in phi.
        for &s in &[-50.0, -1.0, 0.0, 0.7, 20.0] {
            for &phi in &[0.3, 1.0, 2.0, 2.9] {
                let n = |p: f64| p.powi(5) * rupture_fn(p, s);
                let d = 1e-5;
                let want = (n(phi + d) - n(phi - d)) / (2.0 * d);
                let (v, dv) = rupture_n(phi, s);
                assert!((v - n(phi)).abs() <= 1e-14 * (1.0 + s.abs()), "N({phi}, {s})");
                assert!((dv - want).abs() <= 1e-8 * (1.0 + s.abs()), "N'({phi}, {s}): {dv} vs {want}");
            }
        }
    }

    #[test]
    fn rupture_function_has_a_single_root() {
        // The bracket (0, pi) must hold exactly one sign change for any squeeze number.
        for &s in &[-1e4, -100.0, -10.0, -2.0, -0.5, 0.0, 0.5, 2.0, 10.0, 100.0, 1e4] {
            let n = 20_000;
            let phi_lo = (0.1 / f64::max(f64::abs(s), 1.0)).min(1e-3);
            let mut changes = 0;
            let mut prev = rupture_fn(phi_lo, s);
            for i in 1..=n {
                let phi = phi_lo + (PI - phi_lo) * i as f64 / n as f64;
                let cur = rupture_fn(phi, s);
                if (cur > 0.0) != (prev > 0.0) {
                    changes += 1;
                }
                prev = cur;
            }
            assert_eq!(changes, 1, "S = {s}");
        }
    }

    #[test]
    fn load_rises_as_the_film_thins() {
        let c = LineContact { radius: R };
        for &v in &[0.0, -1e-3, 1e-3] {
            let mut prev = 0.0;
            for i in 0..60 {
                let h = 100e-6 * 0.9f64.powi(i);
                let w = c.solve(ETA, 8.0, h, v).load_per_width;
                assert!(w > prev, "v {v}: W'({h}) = {w} <= {prev}");
                prev = w;
            }
        }
    }

    #[test]
    fn load_is_continuous_in_the_squeeze_velocity() {
        // No jump when S changes sign or grows large.
        let c = LineContact { radius: R };
        let mut prev = c.solve(ETA, 5.0, 10e-6, -0.05).load_per_width;
        for i in 1..=1000 {
            let v = -0.05 + 1e-4 * i as f64;
            let w = c.solve(ETA, 5.0, 10e-6, v).load_per_width;
            assert!(w <= prev * (1.0 + 1e-12) && (prev - w) < 0.02 * prev.max(1.0), "jump at v = {v}: {prev} -> {w}");
            prev = w;
        }
    }

    #[test]
    fn effective_film_is_bounded_smooth_and_exact_for_thick_films() {
        let f = 1e-8;
        assert_eq!(effective_film(1e-6, f), 1e-6);
        // At h = 0: h_f (1 + ln(1 + e^-2)/2).
        assert!((effective_film(0.0, f) - f * (1.0 + 0.5 * (-2f64).exp().ln_1p())).abs() < 1e-22);
        assert!(effective_film(-1e-5, f) >= f);
        assert!(effective_film(-1e-5, f) < effective_film(-1e-9, f));
        // Slope against a central difference.
        let (h, d) = (1.3e-8, 1e-13);
        let fd = (effective_film(h + d, f) - effective_film(h - d, f)) / (2.0 * d);
        assert!((effective_film_slope(h, f) - fd).abs() < 1e-6);
    }
}
