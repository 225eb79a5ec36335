//! Greenwood-Tripp rough-surface contact (Greenwood & Tripp 1970; thesis eqs
//! 4.43-4.49; docs/model.md section 6).
//!
//! Statistical functions of a Gaussian asperity height distribution,
//!
//! `F_n(lambda) = (2 pi)^(-1/2) int_lambda^inf (s - lambda)^n exp(-s^2/2) ds`,
//!
//! evaluated **exactly**:
//! - `F_2` by its closed form `F_2 = (1 + lambda^2) Q(lambda) - lambda phi(lambda)`,
//!   `Q = erfc(lambda/sqrt 2)/2`, `phi` the normal density (for `|lambda| <= 10`;
//!   beyond, quadrature avoids the cancellation); on the hot path ([`StatFunctions`])
//!   a Hermite spline of `ln F_2` with exact nodes and slopes ([`f_2_fast`]);
//! - any `F_n`, `n > -1`, by Gauss-Legendre quadrature of
//!   `(2 pi)^(-1/2) int_0^inf 2 u^(2n+1) exp(-(u^2 + lambda)^2 / 2) du` (the
//!   substitution `s - lambda = u^2` makes the integrand smooth);
//! - `F_5/2` (and `F_3/2`) on the hot path by a cubic Hermite spline of `ln F_n`
//!   on `lambda in [-10, 13]` (step 0.01) whose node values and node slopes are
//!   exact: `dF_n / dlambda = -n F_(n-1)`. Outside the table: quadrature.
//!   The tables (`F_5/2`, `F_3/2`, `F_3` by quadrature at 2301 nodes, 22k
//!   instructions a node; `F_2` from its closed form) compute their nodes in
//!   chunks of 32 when first read ([`crate::lazy_grid`]), so a unit pays only
//!   for the range of `lambda` its films reach; the nodes, and every value
//!   interpolated from them, are those of a whole build bit for bit.
//!
//! The Teodorescu et al. (2003) polynomial fits used by the thesis are offered
//! as [`StatFunctions::Teodorescu`] only for `lambda <= 1.5` (they are good to
//! about 3 % there and turn negative above 2.2); above 1.5 the exact functions
//! are used even in that mode.
//!
//! Asperity load and real contact area (thesis eqs 4.43-4.44), composite modulus
//! convention `1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2` (docs/model.md section 6):
//!
//! `W_a = (8 sqrt2 / 15) pi (zeta beta sigma)^2 sqrt(sigma/beta) E* A F_5/2(lambda)`,
//! `A_a = pi^2 (zeta beta sigma)^2 A F_2(lambda)`.
//!
//! [`AsperityModel::Profile`] integrates these over a parabolic face,
//! `lambda(x) = (h_m + x^2/(2R)) / sigma`, instead of applying the minimum-film
//! `lambda` to the whole apparent area ([`AsperityModel::Uniform`], the thesis).
//! Two ways: [`GreenwoodTripp::load_profile`] by a 64-point Gauss rule over the
//! band `lambda < 12` (the ring pack's), and [`GreenwoodTripp::load_profile_closed_form`]
//! (the skirt's): with `x = sqrt(2 R sigma) y`,
//! `int F_n(lambda_m + y^2) dy = B(1/2, n+1) F_(n+1/2)(lambda_m)` over the whole
//! line (swap the integrals: `int (a - y^2)^n dy = B(1/2, n+1) a^(n+1/2)` over
//! `|y| < sqrt(a)`), so the load is `(5 pi/16) F_3`, the area `(16/15) F_5/2`,
//! the load's slope `-(15 pi/16) F_2`: one table evaluation each, where the band
//! lies inside the face ([`GreenwoodTripp::profile_has_closed_form`]; the
//! quadrature elsewhere). Both agree to the quadrature's error (tested).
//!
//! Must never: panic, or return a negative or non-finite value for finite input
//! (a film at or below zero gives a finite, growing load: `F_n(lambda)` grows like
//! `|lambda|^n` for `lambda -> -inf`).

use crate::lazy_grid::LazyGrid;
use crate::quadrature::{gl16, gl64, integrate, integrate_with};
use crate::special::{normal_pdf, normal_q};
use e6_data::admissibility::{self, Inadmissible};
use std::sync::OnceLock;

const INV_SQRT_2PI: f64 = 0.398_942_280_401_432_7;

/// Below this film parameter [`f_n_quadrature`] integrates over the Gaussian in
/// the original variable `s` (deep interference, see there).
const DEEP_INTERFERENCE: f64 = -10.0;

/// `F_n(lambda)` by quadrature, for any order `n > -1/2` (used as the exact reference).
///
/// For `lambda >= -10`: 16-point Gauss-Legendre on 12 panels in `u`, `s - lambda = u^2`.
/// For `lambda < -10` (interference deeper than 10 sigma, reached by the journal
/// bearings beyond eccentricity 1) the integrand in `u` is a narrow peak at
/// `u = sqrt(-lambda)` that the panels no longer resolve; there the integral is
/// taken in `s` over the Gaussian, `s in [-9.5, 9.5]` (the factor
/// `(s - lambda)^n` is smooth there since `s - lambda > 0.5`; the parts cut off
/// carry a weight below `exp(-45)`).
pub fn f_n_quadrature(n: f64, lambda: f64) -> f64 {
    if lambda < DEEP_INTERFERENCE {
        return INV_SQRT_2PI * integrate(|s| (s - lambda).powf(n) * (-0.5 * s * s).exp(), -9.5, 9.5, 12);
    }
    let mut sum = 0.0;
    let scale = u_quadrature(lambda, |u, e| sum += e * u.powf(2.0 * n + 1.0));
    INV_SQRT_2PI * sum * scale
}

/// The nodes of the `u` quadrature of [`f_n_quadrature`] (`lambda >= -10`):
/// calls `node(u, weight * 2 exp(-(u^2 + lambda)^2 / 2) / scale)` and returns
/// `scale` (`exp(-lambda^2 / 2)` for `lambda > 0`, else 1).
fn u_quadrature(lambda: f64, mut node: impl FnMut(f64, f64)) -> f64 {
    // Upper limit in t = s - lambda where the Gaussian factor has dropped by e^-45.
    let t_max = if lambda < 0.0 { -lambda + 9.5 } else { -lambda + (lambda * lambda + 90.0).sqrt() };
    let u_max = t_max.sqrt();
    let (x, w) = gl16();
    let panels = 12;
    let h = u_max / panels as f64;
    for p in 0..panels {
        let mid = h * (p as f64 + 0.5);
        for k in 0..x.len() {
            let u = mid + 0.5 * h * x[k];
            let t = u * u;
            // exp(-(t + lambda)^2/2) = exp(-lambda^2/2) exp(-lambda t - t^2/2) for lambda > 0.
            let expo = if lambda > 0.0 { -(lambda * t + 0.5 * t * t) } else { -0.5 * (t + lambda) * (t + lambda) };
            node(u, w[k] * 0.5 * h * 2.0 * expo.exp());
        }
    }
    if lambda > 0.0 {
        (-0.5 * lambda * lambda).exp()
    } else {
        1.0
    }
}

/// `(F_n, F_(n-1))(lambda)` for `lambda >= -10` by one pass of the quadrature of
/// [`f_n_quadrature`] (the same nodes and weights; the Gaussian factor shared,
/// `u^(2n+1) = u^(2n-1) u^2`, integer powers by `powi`): what a table needs for
/// its node values and node slopes, at half the cost (tested against two
/// calls of [`f_n_quadrature`] to 1e-14 relative).
pub fn f_n_pair_quadrature(n: f64, lambda: f64) -> (f64, f64) {
    if lambda < DEEP_INTERFERENCE {
        return (f_n_quadrature(n, lambda), f_n_quadrature(n - 1.0, lambda));
    }
    let m = 2.0 * n - 1.0;
    let integral = m.fract() == 0.0 && (0.0..=64.0).contains(&m);
    let (mut s_n, mut s_m) = (0.0, 0.0);
    let scale = u_quadrature(lambda, |u, e| {
        let e = e * if integral { u.powi(m as i32) } else { u.powf(m) };
        s_m += e;
        s_n += e * u * u;
    });
    (INV_SQRT_2PI * s_n * scale, INV_SQRT_2PI * s_m * scale)
}

/// `F_2(lambda)`, exact closed form with erfc.
pub fn f_2(lambda: f64) -> f64 {
    if lambda < -13.0 {
        return f_n_deep_interference(2.0, lambda);
    }
    if lambda > 13.0 {
        return f_n_quadrature(2.0, lambda);
    }
    ((1.0 + lambda * lambda) * normal_q(lambda) - lambda * normal_pdf(lambda)).max(0.0)
}

/// `F_1(lambda) = phi(lambda) - lambda Q(lambda)`, exact.
pub fn f_1(lambda: f64) -> f64 {
    if lambda < -13.0 {
        return f_n_deep_interference(1.0, lambda);
    }
    if lambda > 13.0 {
        return f_n_quadrature(1.0, lambda);
    }
    (normal_pdf(lambda) - lambda * normal_q(lambda)).max(0.0)
}

/// Film parameter beyond which the profile integrals of [`GreenwoodTripp`] are
/// cut: `F_n(12) < 1e-33`, nothing left to integrate.
pub const PROFILE_LAMBDA_CUT: f64 = 12.0;

/// Hermite table of ln F_n on a uniform grid, with exact node slopes. The nodes
/// are computed by chunk when first read ([`LazyGrid`]: a run pays for the part
/// of `[-10, 13]` its films reach, 22k instructions a quadrature node; the values
/// are the whole build's bit for bit).
struct Table {
    lo: f64,
    step: f64,
    /// Node `i` at `lambda = lo + step i`: `[ln F_n, d ln F_n / dlambda]`.
    nodes: LazyGrid<2>,
}

const TABLE_LO: f64 = -10.0;
const TABLE_HI: f64 = 13.0;
const TABLE_STEP: f64 = 0.01;

impl Table {
    /// Table of `F_n` from `f`, which returns the exact `(F_n, F_(n-1))`.
    fn build_with(n: f64, f: impl Fn(f64) -> (f64, f64) + Send + Sync + 'static) -> Table {
        let count = ((TABLE_HI - TABLE_LO) / TABLE_STEP).round() as usize + 1;
        let nodes = LazyGrid::new(count, move |i| {
            let l = TABLE_LO + TABLE_STEP * i as f64;
            let (fv, gv) = f(l);
            [fv.ln(), -n * gv / fv]
        });
        Table { lo: TABLE_LO, step: TABLE_STEP, nodes }
    }

    fn build(n: f64) -> Table {
        Table::build_with(n, move |l| f_n_pair_quadrature(n, l))
    }

    /// Returns (F, dF/dlambda) by cubic Hermite interpolation of ln F.
    fn eval(&self, lambda: f64) -> (f64, f64) {
        let s = (lambda - self.lo) / self.step;
        let i = (s.floor() as usize).min(self.nodes.len() - 2);
        let t = s - i as f64;
        let ([y0, d0], [y1, d1]) = self.nodes.get_pair(i);
        let (m0, m1) = (d0 * self.step, d1 * self.step);
        let t2 = t * t;
        let t3 = t2 * t;
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        let y = h00 * y0 + h10 * m0 + h01 * y1 + h11 * m1;
        let dy = ((6.0 * t2 - 6.0 * t) * y0 + (3.0 * t2 - 4.0 * t + 1.0) * m0 + (-6.0 * t2 + 6.0 * t) * y1 + (3.0 * t2 - 2.0 * t) * m1) / self.step;
        let f = y.exp();
        (f, f * dy)
    }
}

fn table_5_2() -> &'static Table {
    static T: OnceLock<Table> = OnceLock::new();
    T.get_or_init(|| Table::build(2.5))
}

fn table_2() -> &'static Table {
    static T: OnceLock<Table> = OnceLock::new();
    T.get_or_init(|| Table::build_with(2.0, |l| (f_2(l), f_1(l))))
}

/// `F_2(lambda)` on the hot path: Hermite spline of `ln F_2` whose nodes are the
/// closed form [`f_2`] and whose slopes are the exact `-2 F_1 / F_2` (inside
/// [-10, 13]; the closed form or quadrature outside). Tested against [`f_2`] to 1e-9.
pub fn f_2_fast(lambda: f64) -> f64 {
    if (TABLE_LO..TABLE_HI).contains(&lambda) {
        table_2().eval(lambda).0
    } else {
        f_2(lambda)
    }
}

fn table_3_2() -> &'static Table {
    static T: OnceLock<Table> = OnceLock::new();
    T.get_or_init(|| Table::build(1.5))
}

/// `F_n(lambda)` in deep interference (`lambda < -10`), by the moment expansion
/// of `E[(s - lambda)^n]`, `s ~ N(0, 1)`:
/// `F_n = sum_k C(n, 2k) (2k - 1)!! |lambda|^(n - 2k)` (binomial series of
/// `|lambda|^n (1 + s/|lambda|)^n` with the Gaussian moments `E[s^2k] = (2k-1)!!`).
/// The part of the Gaussian with `s < lambda`, where `(s - lambda)^n` would be
/// cut, weighs below `exp(-50)`; the series is asymptotic, but its terms fall
/// by about `n^2 / lambda^2` each up to `k ~ lambda^2 / 2` (50 at `lambda = -10`),
/// so summing until a term is below `1e-17` of the sum is exact to round-off.
/// A closed form instead of the 192-point quadrature: the ring and the
/// bearings beyond eccentricity 1 live there (tested against the quadrature).
pub fn f_n_deep_interference(n: f64, lambda: f64) -> f64 {
    let a = -lambda;
    let inv2 = 1.0 / (a * a);
    let (mut sum, mut term) = (1.0, 1.0);
    for k in 1..40 {
        let kf = k as f64;
        // C(n, 2k) (2k-1)!! / C(n, 2k-2) (2k-3)!! = (n-2k+2)(n-2k+1) / (2k (2k-1)) (2k-1)
        term *= (n - 2.0 * kf + 2.0) * (n - 2.0 * kf + 1.0) / (2.0 * kf) * inv2;
        sum += term;
        if term.abs() < 1e-17 * sum.abs() {
            break;
        }
    }
    // |lambda|^n: half-integer orders (the Greenwood-Tripp 3/2, 5/2) without powf.
    let an = if (2.0 * n).fract() == 0.0 && n.fract() != 0.0 && n > 0.0 { a.powi(n.floor() as i32) * a.sqrt() } else { a.powf(n) };
    an * sum
}

/// `F_n(lambda)` on the hot path: the spline `table` (of order `n`) inside
/// [-10, 13], the deep-interference expansion below, quadrature above.
fn f_n_fast(n: f64, table: fn() -> &'static Table, lambda: f64) -> f64 {
    if (TABLE_LO..TABLE_HI).contains(&lambda) {
        table().eval(lambda).0
    } else if lambda < TABLE_LO {
        f_n_deep_interference(n, lambda)
    } else {
        f_n_quadrature(n, lambda)
    }
}

/// `F_5/2(lambda)` (exact function: spline with exact nodes and slopes inside
/// [-10, 13], the deep-interference expansion below, quadrature above).
pub fn f_5_2(lambda: f64) -> f64 {
    f_n_fast(2.5, table_5_2, lambda)
}

/// `F_3/2(lambda)` (same method as [`f_5_2`]).
pub fn f_3_2(lambda: f64) -> f64 {
    f_n_fast(1.5, table_3_2, lambda)
}

fn table_3() -> &'static Table {
    static T: OnceLock<Table> = OnceLock::new();
    T.get_or_init(|| Table::build(3.0))
}

/// `F_3(lambda)` (same method as [`f_5_2`]: spline of `ln F_3` with exact nodes
/// and slopes `-3 F_2 / F_3` inside [-10, 13]). The band integral of `F_5/2`
/// over a parabolic face is `(5 pi / 16) F_3` ([`GreenwoodTripp::load_profile_closed_form`]).
pub fn f_3(lambda: f64) -> f64 {
    f_n_fast(3.0, table_3, lambda)
}

/// `B(1/2, n + 1) = int_{-1}^{1} (1 - y^2)^n dy` for the orders the profile
/// integrals need: `int_{-inf}^{inf} F_n(lambda + y^2) dy = B(1/2, n + 1) F_(n+1/2)(lambda)`
/// (module docs). `B(1/2, 7/2) = Gamma(1/2) Gamma(7/2) / Gamma(4) = 5 pi / 16`.
pub const BAND_FACTOR_5_2: f64 = 5.0 * std::f64::consts::PI / 16.0;
/// `B(1/2, 3) = Gamma(1/2) Gamma(3) / Gamma(7/2) = 16 / 15` (the band integral of `F_2` is `16/15 F_5/2`).
pub const BAND_FACTOR_2: f64 = 16.0 / 15.0;
/// `B(1/2, 5/2) = Gamma(1/2) Gamma(5/2) / Gamma(3) = 3 pi / 8` (the band integral of `F_3/2` is `3 pi/8 F_2`).
pub const BAND_FACTOR_3_2: f64 = 3.0 * std::f64::consts::PI / 8.0;

/// Teodorescu et al. (2003) fit of `F_5/2` (thesis eq. 4.48); valid for lambda <= 1.5 only.
pub fn teodorescu_f_5_2(l: f64) -> f64 {
    ((((-0.0046 * l + 0.0574) * l - 0.2958) * l + 0.7844) * l - 1.0776) * l + 0.6167
}

/// Teodorescu et al. (2003) fit of `F_2` (thesis eq. 4.49); valid for lambda <= 1.5 only.
pub fn teodorescu_f_2(l: f64) -> f64 {
    ((((-0.0018 * l + 0.0281) * l - 0.1728) * l + 0.5258) * l - 0.8043) * l + 0.5003
}

/// Which statistical functions to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
pub enum StatFunctions {
    /// The exact functions (default).
    #[default]
    Exact,
    /// The thesis's polynomial fits for `0 <= lambda <= 1.5`, the exact functions elsewhere.
    Teodorescu,
}

impl StatFunctions {
    pub fn f_5_2(self, lambda: f64) -> f64 {
        match self {
            StatFunctions::Teodorescu if (0.0..=1.5).contains(&lambda) => teodorescu_f_5_2(lambda).max(0.0),
            _ => f_5_2(lambda),
        }
    }
    pub fn f_2(self, lambda: f64) -> f64 {
        match self {
            StatFunctions::Teodorescu if (0.0..=1.5).contains(&lambda) => teodorescu_f_2(lambda).max(0.0),
            _ => f_2_fast(lambda),
        }
    }
}

/// How the asperity load is distributed over a contact face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
pub enum AsperityModel {
    /// Integrate over the parabolic face, `lambda(x) = (h_m + x^2/2R)/sigma` (default).
    #[default]
    Profile,
    /// Minimum-film `lambda` over the whole apparent area (the thesis).
    Uniform,
}

/// Greenwood-Tripp surface data.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GreenwoodTripp {
    /// Composite RMS roughness sigma \[m\].
    pub sigma: f64,
    /// Roughness parameter zeta*beta*sigma \[-\].
    pub zeta_beta_sigma: f64,
    /// Asperity slope parameter sigma/beta \[-\].
    pub sigma_over_beta: f64,
    /// Composite modulus E* with `1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2` \[Pa\].
    pub e_star: f64,
    /// Which statistical functions.
    pub functions: StatFunctions,
}

/// Film parameter above which [`GreenwoodTripp::pressure`] returns exactly zero:
/// `F_5/2(8) = 1.2e-17`, i.e. `2e-17` of its value at contact `F_5/2(0) = 0.617`
/// (asymptote `F_n(l) ~ Gamma(n+1) phi(l) / l^(n+1)`), negligible against any film pressure.
pub const PRESSURE_LAMBDA_CUT: f64 = 8.0;

/// Composite modulus `E* = 1 / ((1-nu1^2)/E1 + (1-nu2^2)/E2)` \[Pa\].
pub fn composite_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> f64 {
    1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)
}

impl GreenwoodTripp {
    /// Check the surface data: `sigma`, `zeta_beta_sigma` and `sigma_over_beta`
    /// positive and finite, and the composite modulus positive and finite
    /// (refused under `modulus_parameter`, the parameter a user set it through).
    pub fn validate(&self, modulus_parameter: &str) -> Result<(), Inadmissible> {
        admissibility::each(
            &[("sigma", self.sigma), ("zeta_beta_sigma", self.zeta_beta_sigma), ("sigma_over_beta", self.sigma_over_beta)],
            |v| v > 0.0 && v.is_finite(),
            "must be positive and finite",
        )?;
        if !(self.e_star > 0.0 && self.e_star.is_finite()) {
            return Err(Inadmissible::new(modulus_parameter, self.e_star, "composite modulus must be positive (check E and nu of both materials)"));
        }
        Ok(())
    }

    /// Set the composite modulus from the two materials ([`composite_modulus`]).
    pub fn set_materials(&mut self, e1: f64, nu1: f64, e2: f64, nu2: f64) {
        self.e_star = composite_modulus(e1, nu1, e2, nu2);
    }

    /// Use the thesis polynomial fits for F_5/2, F_2 (within lambda <= 1.5), or the exact integrals.
    pub fn set_teodorescu(&mut self, on: bool) {
        self.functions = if on { StatFunctions::Teodorescu } else { StatFunctions::Exact };
    }

    /// The E6 skirt data (thesis Table 5.9): sigma 2 um, zeta beta sigma 0.055,
    /// sigma/beta 1e-3, liner steel 200 GPa / 0.3, piston aluminium 70 GPa / 0.33.
    pub fn e6_skirt() -> Self {
        GreenwoodTripp {
            sigma: 2e-6,
            zeta_beta_sigma: 0.055,
            sigma_over_beta: 1e-3,
            e_star: composite_modulus(200e9, 0.3, 70e9, 0.33),
            functions: StatFunctions::Exact,
        }
    }

    /// Nominal asperity pressure per unit `F_5/2`: `(8 sqrt2/15) pi (zbs)^2 sqrt(s/b) E*` \[Pa\].
    pub fn load_coefficient(&self) -> f64 {
        8.0 * std::f64::consts::SQRT_2 / 15.0 * std::f64::consts::PI * self.zeta_beta_sigma.powi(2) * self.sigma_over_beta.sqrt() * self.e_star
    }

    /// Real-area fraction per unit `F_2`: `pi^2 (zbs)^2` \[-\].
    pub fn area_coefficient(&self) -> f64 {
        std::f64::consts::PI.powi(2) * self.zeta_beta_sigma.powi(2)
    }

    /// Nominal asperity pressure of a local film `h` \[m\] (negative: interference),
    /// `p_a(h) = (8 sqrt2/15) pi (zbs)^2 sqrt(s/b) E* F_5/2(h / sigma)` \[Pa\]
    /// (thesis eq. 4.44 per unit apparent area); exactly 0 for
    /// `h / sigma > PRESSURE_LAMBDA_CUT` (and for a NaN film).
    pub fn pressure(&self, h: f64) -> f64 {
        let lambda = self.lambda(h);
        if !(lambda <= PRESSURE_LAMBDA_CUT) {
            return 0.0;
        }
        self.load_coefficient() * self.functions.f_5_2(lambda)
    }

    /// Radial asperity force \[N\] on a journal of radius `radius`, length `length`
    /// in a bushing of radial clearance `clearance`, at eccentricity ratio `eps`
    /// (may exceed 1), in the line-of-centres frame (`e_r` from the bushing
    /// centre to the journal centre; negative = towards the bushing centre):
    ///
    /// `F_r = R L integral_0^2pi p_a(c (1 + eps cos theta)) cos theta dtheta`,
    ///
    /// `theta` from the position of maximum film (the tangential force is zero by
    /// symmetry). Evaluated on the exact arc where `h < PRESSURE_LAMBDA_CUT sigma`,
    /// `cos theta < (8 sigma / c - 1) / eps`, by the 64-point Gauss-Legendre rule;
    /// exactly 0 when that arc is empty, for `eps <= 0` and for `zeta_beta_sigma = 0`.
    /// Used by both journal-bearing units.
    pub fn journal_radial_force(&self, radius: f64, length: f64, clearance: f64, eps: f64) -> f64 {
        if self.zeta_beta_sigma == 0.0 || !(eps > 0.0) {
            return 0.0;
        }
        let kc = (PRESSURE_LAMBDA_CUT * self.sigma / clearance - 1.0) / eps;
        if !(kc > -1.0) {
            return 0.0;
        }
        let t1 = if kc >= 1.0 { 0.0 } else { kc.acos() };
        let t2 = 2.0 * std::f64::consts::PI - t1;
        let fr = integrate_with(gl64(), |t| self.pressure(clearance * (1.0 + eps * t.cos())) * t.cos(), t1, t2, 1);
        radius * length * fr
    }

    /// Film parameter `lambda = h / sigma`.
    pub fn lambda(&self, h: f64) -> f64 {
        h / self.sigma
    }

    /// Asperity load \[N\] on apparent area `area` at uniform film `h` (thesis eq. 4.44).
    pub fn load_uniform(&self, h: f64, area: f64) -> f64 {
        self.load_coefficient() * area * self.functions.f_5_2(self.lambda(h))
    }

    /// Real contact area \[m^2\] on apparent area `area` at uniform film `h` (thesis eq. 4.43).
    pub fn area_uniform(&self, h: f64, area: f64) -> f64 {
        self.area_coefficient() * area * self.functions.f_2(self.lambda(h))
    }

    /// `int_{-half_len}^{half_len} F(lambda(x)) dx` over a parabolic face
    /// `h(x) = h_m + x^2/(2R)` (symmetric about the minimum film), cut where
    /// `lambda > PROFILE_LAMBDA_CUT`: 4 panels of 16 Gauss points graded towards
    /// the minimum film.
    pub fn profile_integral<F: Fn(f64) -> f64>(&self, f: F, h_m: f64, radius: f64, half_len: f64) -> f64 {
        let l_m = self.lambda(h_m);
        if l_m >= PROFILE_LAMBDA_CUT {
            return 0.0;
        }
        let x_end = (2.0 * radius * self.sigma * (PROFILE_LAMBDA_CUT - l_m)).sqrt().min(half_len);
        // Panels graded towards the minimum film.
        let (x, w) = gl16();
        let mut sum = 0.0;
        let edges = [0.0, 0.1, 0.25, 0.5, 1.0];
        for p in 0..edges.len() - 1 {
            let (a, b) = (edges[p] * x_end, edges[p + 1] * x_end);
            let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
            for k in 0..x.len() {
                let xx = mid + half * x[k];
                sum += w[k] * half * f(l_m + xx * xx / (2.0 * radius * self.sigma));
            }
        }
        2.0 * sum
    }

    /// Asperity load \[N\] over a parabolic face of radius `radius`, axial extent
    /// `2 half_len` and width `width`, minimum film `h_m`.
    pub fn load_profile(&self, h_m: f64, radius: f64, half_len: f64, width: f64) -> f64 {
        self.load_coefficient() * width * self.profile_integral(|l| self.functions.f_5_2(l), h_m, radius, half_len)
    }

    /// Real contact area \[m^2\] over a parabolic face (as [`Self::load_profile`]).
    pub fn area_profile(&self, h_m: f64, radius: f64, half_len: f64, width: f64) -> f64 {
        self.area_coefficient() * width * self.profile_integral(|l| self.functions.f_2(l), h_m, radius, half_len)
    }

    /// Whether the profile integrals at minimum film `h_m` have the closed forms of
    /// [`Self::load_profile_closed_form`]: exact statistical functions
    /// ([`StatFunctions::Exact`]) and the band where `lambda(x) < PROFILE_LAMBDA_CUT`
    /// wholly inside the face, `2 R sigma (12 - lambda_m) <= half_len^2` (false for a NaN film).
    pub fn profile_has_closed_form(&self, h_m: f64, radius: f64, half_len: f64) -> bool {
        self.functions == StatFunctions::Exact && 2.0 * radius * self.sigma * (PROFILE_LAMBDA_CUT - self.lambda(h_m)) <= half_len * half_len
    }

    /// `sqrt(2 R sigma)`: the face coordinate per unit of `y`, `lambda(x) = lambda_m + y^2`.
    fn band_scale(&self, radius: f64) -> f64 {
        (2.0 * radius * self.sigma).sqrt()
    }

    /// [`Self::load_profile`] in closed form where [`Self::profile_has_closed_form`]
    /// (else `load_profile` itself): with `x = sqrt(2 R sigma) y`,
    /// `int F_5/2(lambda_m + x^2/(2 R sigma)) dx = sqrt(2 R sigma) (5 pi/16) F_3(lambda_m)`
    /// over the whole line (module docs). It leaves out what lies beyond
    /// `lambda = 12` (below `1e-33` of the contact value `F_3(0)`), so it differs from
    /// the quadrature by that and by the quadrature's own error (tested:
    /// `profile_closed_form_matches_the_quadrature`); one table evaluation instead of 64.
    /// Exactly 0 for `lambda_m >= 12`, as `load_profile`.
    pub fn load_profile_closed_form(&self, h_m: f64, radius: f64, half_len: f64, width: f64) -> f64 {
        let l_m = self.lambda(h_m);
        if l_m >= PROFILE_LAMBDA_CUT {
            return 0.0;
        }
        if !self.profile_has_closed_form(h_m, radius, half_len) {
            return self.load_profile(h_m, radius, half_len, width);
        }
        self.load_coefficient() * width * self.band_scale(radius) * BAND_FACTOR_5_2 * f_3(l_m)
    }

    /// [`Self::area_profile`] in closed form (as [`Self::load_profile_closed_form`]):
    /// `sqrt(2 R sigma) (16/15) F_5/2(lambda_m)`.
    pub fn area_profile_closed_form(&self, h_m: f64, radius: f64, half_len: f64, width: f64) -> f64 {
        let l_m = self.lambda(h_m);
        if l_m >= PROFILE_LAMBDA_CUT {
            return 0.0;
        }
        if !self.profile_has_closed_form(h_m, radius, half_len) {
            return self.area_profile(h_m, radius, half_len, width);
        }
        self.area_coefficient() * width * self.band_scale(radius) * BAND_FACTOR_2 * f_5_2(l_m)
    }

    /// `d/dh_m` of [`Self::load_profile_closed_form`] where it has its closed form
    /// (`None` elsewhere): `dF_3/dlambda = -3 F_2`, so
    /// `dW_a/dh = -C b sqrt(2 R sigma) (15 pi/16) F_2(lambda_m) / sigma`
    /// (`3 B(1/2, 7/2) = 5/2 B(1/2, 5/2)`: the same as differentiating under the
    /// integral, `-5/2` times the band integral of `F_3/2`); 0 for `lambda_m >= 12`.
    pub fn load_profile_closed_form_slope(&self, h_m: f64, radius: f64, half_len: f64, width: f64) -> Option<f64> {
        let l_m = self.lambda(h_m);
        if l_m >= PROFILE_LAMBDA_CUT {
            return Some(0.0);
        }
        if !self.profile_has_closed_form(h_m, radius, half_len) {
            return None;
        }
        Some(-3.0 * self.load_coefficient() * width * self.band_scale(radius) * BAND_FACTOR_5_2 * f_2_fast(l_m) / self.sigma)
    }

    /// Asperity load and real contact area for the chosen model, the profile
    /// integrals in closed form ([`Self::load_profile_closed_form`]).
    pub fn load_and_area_closed_form(&self, model: AsperityModel, h_m: f64, radius: f64, half_len: f64, width: f64) -> (f64, f64) {
        match model {
            AsperityModel::Profile => (self.load_profile_closed_form(h_m, radius, half_len, width), self.area_profile_closed_form(h_m, radius, half_len, width)),
            AsperityModel::Uniform => self.load_and_area(model, h_m, radius, half_len, width),
        }
    }

    /// Asperity load for the chosen model, the profile integral in closed form.
    pub fn load_profile_or_uniform_closed_form(&self, model: AsperityModel, h_m: f64, radius: f64, half_len: f64, width: f64) -> f64 {
        match model {
            AsperityModel::Profile => self.load_profile_closed_form(h_m, radius, half_len, width),
            AsperityModel::Uniform => self.load_profile_or_uniform(model, h_m, radius, half_len, width),
        }
    }

    /// Asperity load \[N\] for the chosen model (as [`Self::load_and_area`], without the area).
    pub fn load_profile_or_uniform(&self, model: AsperityModel, h_m: f64, radius: f64, half_len: f64, width: f64) -> f64 {
        match model {
            AsperityModel::Profile => self.load_profile(h_m, radius, half_len, width),
            AsperityModel::Uniform => self.load_uniform(h_m, 2.0 * half_len * width),
        }
    }

    /// Load and area for the chosen model.
    pub fn load_and_area(&self, model: AsperityModel, h_m: f64, radius: f64, half_len: f64, width: f64) -> (f64, f64) {
        match model {
            AsperityModel::Profile => (self.load_profile(h_m, radius, half_len, width), self.area_profile(h_m, radius, half_len, width)),
            AsperityModel::Uniform => {
                let area = 2.0 * half_len * width;
                (self.load_uniform(h_m, area), self.area_uniform(h_m, area))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lazy_table_nodes_are_the_quadrature_values_and_fill_only_where_read() {
        // Reference: f_n_pair_quadrature called directly at the node's lambda
        // (the definition of node i: [ln F_n, -n F_(n-1) / F_n] at -10 + 0.01 i).
        let n = 3.0;
        let table = Table::build(n);
        assert_eq!(table.nodes.chunks_filled(), 0, "nothing is computed before the first read");
        let (f, _) = table.eval(5.004);
        // lambda = 5.004 lies in cell 1500 (nodes 1500 and 1501): both in chunk 46 (1472..1504).
        assert_eq!(table.nodes.chunks_filled(), 1);
        assert!(((f - f_n_quadrature(n, 5.004)) / f).abs() < 1e-9, "the spline still interpolates F_3");
        for i in [0, 31, 32, 1499, 1500, 1501, 1503, 1504, 2299, 2300] {
            let l = TABLE_LO + TABLE_STEP * i as f64;
            let (fv, gv) = f_n_pair_quadrature(n, l);
            let want = [fv.ln(), -n * gv / fv];
            assert_eq!(table.nodes.get(i).map(f64::to_bits), want.map(f64::to_bits), "node {i}");
        }
        // A read across a chunk boundary (cell 1503: nodes 1503 and 1504) equals the
        // interpolation of a table built whole.
        let whole = Table::build(n);
        whole.nodes.fill_all();
        for l in [5.0305, -9.995, 12.9999, 0.0, 3.2] {
            assert_eq!(table.eval(l).0.to_bits(), whole.eval(l).0.to_bits(), "lambda {l}");
            assert_eq!(table.eval(l).1.to_bits(), whole.eval(l).1.to_bits(), "lambda {l}");
        }
    }

    #[test]
    fn pair_quadrature_is_two_single_quadratures() {
        for n in [2.5, 1.5, 2.0, 1.0] {
            for i in 0..=230 {
                let l = -10.0 + 0.1 * i as f64 + 0.003;
                let (a, b) = f_n_pair_quadrature(n, l);
                let (wa, wb) = (f_n_quadrature(n, l), f_n_quadrature(n - 1.0, l));
                assert!(((a - wa) / wa).abs() < 1e-14 && ((b - wb) / wb).abs() < 1e-14, "n {n} lambda {l}: {a} {wa} {b} {wb}");
            }
        }
    }

    /// The E6 data pass; a NaN roughness, a zero slope parameter and an
    /// impossible modulus (nu > 1 makes 1 - nu^2 < 0 on both sides) are
    /// refused under their own names, the modulus under the caller's name.
    #[test]
    fn validate_names_the_bad_surface_parameter() {
        assert!(GreenwoodTripp::e6_skirt().validate("e_liner").is_ok());
        let mut gt = GreenwoodTripp::e6_skirt();
        gt.sigma = f64::NAN;
        assert_eq!(gt.validate("e_liner").unwrap_err().parameter, "sigma");
        let mut gt = GreenwoodTripp::e6_skirt();
        gt.sigma_over_beta = 0.0;
        assert_eq!(gt.validate("e_liner").unwrap_err().parameter, "sigma_over_beta");
        let mut gt = GreenwoodTripp::e6_skirt();
        gt.set_materials(200e9, 1.5, 70e9, 1.5);
        assert!(gt.e_star < 0.0);
        assert_eq!(gt.validate("e_ring").unwrap_err().parameter, "e_ring");
    }

    /// Independent reference: composite Simpson in the original variable s on
    /// [lambda, lambda + 40] with 200 000 intervals (no substitution, no Gauss rule).
    fn simpson_f_n(n: f64, lambda: f64) -> f64 {
        let m = 200_000;
        let (a, b) = (lambda, lambda + 40.0);
        let h = (b - a) / m as f64;
        let g = |s: f64| (s - lambda).max(0.0).powf(n) * (-0.5 * s * s).exp();
        let mut sum = g(a) + g(b);
        for i in 1..m {
            let s = a + h * i as f64;
            sum += if i % 2 == 1 { 4.0 } else { 2.0 } * g(s);
        }
        sum * h / 3.0 / (2.0 * std::f64::consts::PI).sqrt()
    }

    #[test]
    fn deep_interference_expansion_matches_the_quadrature() {
        // Reference: f_n_quadrature's Gauss integral in s over [-9.5, 9.5] (an
        // independent method); the expansion is exact up to round-off there.
        for n in [1.0, 1.5, 2.0, 2.5] {
            for l in [-10.0, -10.5, -12.0, -15.0, -20.0, -40.0, -100.0] {
                let (e, q) = (f_n_deep_interference(n, l), f_n_quadrature(n, l - 1e-12));
                assert!((e - q).abs() <= 1e-12 * q, "n {n}, lambda {l}: {e} vs {q}");
            }
        }
        // Integer n: the series terminates (F_2 = lambda^2 + 1 exactly for s ~ N(0,1)).
        assert!((f_n_deep_interference(2.0, -20.0) - 401.0).abs() < 1e-12);
        // Continuous with the table at its lower end.
        let (below, above) = (f_5_2(-10.0 - 1e-12), f_5_2(-10.0));
        assert!((below - above).abs() <= 1e-9 * above, "{below} vs {above}");
    }

    #[test]
    fn f_2_closed_form_matches_independent_quadrature() {
        for &l in &[-3.0, -1.0, 0.0, 0.5, 1.0, 2.0, 3.0, 4.0] {
            let (got, want) = (f_2(l), simpson_f_n(2.0, l));
            assert!(((got - want) / want).abs() < 1e-9, "F_2({l}) = {got}, Simpson {want}");
        }
    }

    #[test]
    fn f_5_2_matches_independent_quadrature() {
        // Simpson converges only as h^3.5 at the s^(5/2) end point: 1e-7 is its accuracy here.
        for &l in &[-4.0, -1.3, 0.0, 0.37, 1.0, 1.5, 2.2, 3.0, 4.0] {
            let (got, want) = (f_5_2(l), simpson_f_n(2.5, l));
            assert!(((got - want) / want).abs() < 1e-7, "F_5/2({l}) = {got}, Simpson {want}");
        }
    }

    #[test]
    fn f_n_at_zero_equals_the_gamma_function_value() {
        // F_n(0) = 2^((n-1)/2) Gamma((n+1)/2) / sqrt(2 pi); Gamma(7/4) = 0.919062526848883,
        // Gamma(3/2) = sqrt(pi)/2 -> F_2(0) = 1/2, F_5/2(0) = 0.616634...
        let want_52 = 2f64.powf(0.75) * 0.919_062_526_848_883 / (2.0 * std::f64::consts::PI).sqrt();
        assert!((f_5_2(0.0) - want_52).abs() < 1e-12, "{}", f_5_2(0.0));
        assert!((f_2(0.0) - 0.5).abs() < 1e-15);
        assert!((f_1(0.0) - INV_SQRT_2PI).abs() < 1e-15);
    }

    #[test]
    fn spline_matches_quadrature_between_nodes() {
        // Off-node points: the Hermite splines against the exact functions they were built from.
        for i in 0..230 {
            let l = -9.97 + 0.0997 * i as f64 + 0.0031;
            let (s, q) = (f_5_2(l), f_n_quadrature(2.5, l));
            assert!(((s - q) / q).abs() < 1e-9, "F_5/2 at lambda {l}: {s} vs {q}");
            let (s2, c2) = (f_2_fast(l), f_2(l));
            assert!(((s2 - c2) / c2).abs() < 1e-9, "F_2 at lambda {l}: {s2} vs {c2}");
        }
    }

    #[test]
    fn f_3_spline_matches_quadrature_between_nodes() {
        // Reference: f_n_quadrature(3, .) (the table's nodes come from the pair
        // quadrature; here off-node points, 0.31 of a step from the nearest node).
        let mut worst: f64 = 0.0;
        for i in 0..2300 {
            let l = -10.0 + 0.01 * i as f64 + 0.0031;
            let (s, q) = (f_3(l), f_n_quadrature(3.0, l));
            worst = worst.max(((s - q) / q).abs());
        }
        eprintln!("F_3 spline, worst relative error off the nodes: {worst:e}");
        // Measured 6.3e-13 (the ln F_3 spline's h^4 error).
        assert!(worst < 2e-12, "{worst}");
        // Closed form at 0: F_3(0) = 2^1 Gamma(2) / sqrt(2 pi) = 2 / sqrt(2 pi).
        assert!((f_3(0.0) - 2.0 * INV_SQRT_2PI).abs() < 1e-12);
        // Deep interference: the series terminates, F_3 = a^3 + 3a (E[(a + s)^3], s ~ N(0, 1)).
        assert!((f_3(-20.0) - 8060.0).abs() < 1e-9);
    }

    #[test]
    fn band_factors_are_the_beta_integrals() {
        // Reference: composite Simpson of int_{-1}^{1} (1 - y^2)^n dy in y (no Gamma
        // function), 2e5 intervals; the (1 - y^2)^n end points limit it to about 1e-11.
        let simpson = |n: f64| {
            let m = 200_000;
            let h = 2.0 / m as f64;
            let g = |y: f64| (1.0 - y * y).max(0.0).powf(n);
            let mut sum = g(-1.0) + g(1.0);
            for i in 1..m {
                sum += if i % 2 == 1 { 4.0 } else { 2.0 } * g(-1.0 + h * i as f64);
            }
            sum * h / 3.0
        };
        for (n, factor) in [(2.5, BAND_FACTOR_5_2), (2.0, BAND_FACTOR_2), (1.5, BAND_FACTOR_3_2)] {
            let want = simpson(n);
            assert!(((factor - want) / want).abs() < 1e-11, "n {n}: {factor} vs {want}");
        }
        // 3 B(1/2, 7/2) = 5/2 B(1/2, 5/2): the slope of the F_5/2 band is -5/2 times the F_3/2 band.
        assert!((3.0 * BAND_FACTOR_5_2 - 2.5 * BAND_FACTOR_3_2).abs() < 1e-15);
    }

    /// Reference for the profile integrals: composite Simpson in `x` over the
    /// band `lambda(x) < 12` (capped at the face), 20 000 intervals, of the exact
    /// function by quadrature (independent of the closed form and of the 64-point rule).
    fn simpson_profile(gt: &GreenwoodTripp, n: f64, h_m: f64, r: f64, half: f64) -> f64 {
        let l_m = gt.lambda(h_m);
        let xe = (2.0 * r * gt.sigma * (12.0 - l_m)).sqrt().min(half);
        let m = 20_000;
        let dx = xe / m as f64;
        let g = |x: f64| f_n_quadrature(n, l_m + x * x / (2.0 * r * gt.sigma));
        let mut s = g(0.0) + g(xe);
        for i in 1..m {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * g(dx * i as f64);
        }
        2.0 * s * dx / 3.0
    }

    #[test]
    fn profile_closed_form_matches_the_quadrature() {
        // The E6 skirt face (R 0.5 m, L/2 10 mm, b 58 mm) and the E6 ring face
        // (R 10 mm, h/2 1.5 mm, sigma 0.4 um), films from deep interference to the
        // cut. References: the 64-point rule of load_profile / area_profile, and
        // Simpson (simpson_profile).
        let skirt = GreenwoodTripp::e6_skirt();
        let ring = GreenwoodTripp { sigma: 0.4e-6, ..GreenwoodTripp::e6_skirt() };
        let (mut worst_gauss, mut worst_gauss_film, mut worst_simpson): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for (gt, r, half, b) in [(skirt, 0.5, 0.01, 0.058), (ring, 0.01, 1.5e-3, 0.232)] {
            for i in 0..=100 {
                let l = -30.0 + 0.4 * i as f64 + 0.013; // -29.987 .. 10.013
                let h = l * gt.sigma;
                assert!(gt.profile_has_closed_form(h, r, half));
                let (w, a) = (gt.load_profile_closed_form(h, r, half, b), gt.area_profile_closed_form(h, r, half, b));
                let (wq, aq) = (gt.load_profile(h, r, half, b), gt.area_profile(h, r, half, b));
                let e = ((w - wq) / wq).abs().max(((a - aq) / aq).abs());
                worst_gauss = worst_gauss.max(e);
                if l > -5.0 {
                    worst_gauss_film = worst_gauss_film.max(e);
                }
                if i % 10 == 0 {
                    let ws = gt.load_coefficient() * b * simpson_profile(&gt, 2.5, h, r, half);
                    let as_ = gt.area_coefficient() * b * simpson_profile(&gt, 2.0, h, r, half);
                    worst_simpson = worst_simpson.max(((w - ws) / ws).abs()).max(((a - as_) / as_).abs());
                }
            }
        }
        eprintln!("profile closed form vs the 64-point rule: {worst_gauss:e} (lambda > -5: {worst_gauss_film:e}); vs Simpson: {worst_simpson:e}");
        // Measured: against Simpson 1.9e-11 everywhere. Against the 64-point rule
        // 3.9e-11 for lambda > -5 (films above -10 um on the skirt) and 2.0e-6 in
        // deep interference (lambda -27: the rule's own error on the long band,
        // where Simpson agrees with the closed form).
        assert!(worst_simpson < 6e-11, "{worst_simpson}");
        assert!(worst_gauss_film < 1.2e-10, "{worst_gauss_film}");
        assert!(worst_gauss < 6e-6, "{worst_gauss}");
        // Beyond the cut: exactly zero, as the quadrature.
        assert_eq!(skirt.load_profile_closed_form(12.0 * skirt.sigma, 0.5, 0.01, 0.058), 0.0);
        assert_eq!(skirt.area_profile_closed_form(30e-6, 0.5, 0.01, 0.058), 0.0);
        assert_eq!(skirt.load_profile_closed_form_slope(30e-6, 0.5, 0.01, 0.058), Some(0.0));
    }

    #[test]
    fn profile_closed_form_falls_back_to_the_quadrature_where_the_face_cuts_the_band() {
        // Skirt face: 2 R sigma (12 - lambda) > (L/2)^2 for lambda < 12 - 50 = -38, and
        // the Teodorescu fits have no closed form: there the quadrature itself, bit for bit.
        let gt = GreenwoodTripp::e6_skirt();
        let (r, half, b) = (0.5, 0.01, 0.058);
        for h in [-80e-6, -76.1e-6] {
            assert!(!gt.profile_has_closed_form(h, r, half));
            assert_eq!(gt.load_profile_closed_form(h, r, half, b), gt.load_profile(h, r, half, b));
            assert_eq!(gt.area_profile_closed_form(h, r, half, b), gt.area_profile(h, r, half, b));
            assert_eq!(gt.load_profile_closed_form_slope(h, r, half, b), None);
        }
        assert!(gt.profile_has_closed_form(-75.9e-6, r, half));
        // At the switch (h = -76 um) the two agree to the quadrature's accuracy there:
        // a step of 4.4e-8 of the load (measured), in interference no skirt reaches.
        let hs = (12.0 - half * half / (2.0 * r * gt.sigma)) * gt.sigma;
        let (above, below) = (gt.load_profile_closed_form(hs + 1e-15, r, half, b), gt.load_profile_closed_form(hs - 1e-15, r, half, b));
        assert!(((above - below) / below).abs() < 1.3e-7, "{above} vs {below}");
        let mut fits = gt;
        fits.functions = StatFunctions::Teodorescu;
        assert!(!fits.profile_has_closed_form(1e-6, r, half));
        assert_eq!(fits.load_profile_closed_form(1e-6, r, half, b), fits.load_profile(1e-6, r, half, b));
        assert!(!gt.profile_has_closed_form(f64::NAN, r, half));
    }

    #[test]
    fn profile_closed_form_slope_matches_differences_of_the_load() {
        // Reference: Richardson-extrapolated central difference of load_profile_closed_form
        // in h (step 1e-3 sigma), lambda from -29 to 11.
        let gt = GreenwoodTripp::e6_skirt();
        let (r, half, b) = (0.5, 0.01, 0.058);
        let w = |h: f64| gt.load_profile_closed_form(h, r, half, b);
        let mut worst: f64 = 0.0;
        for i in 0..=40 {
            let h = (-29.0 + i as f64 + 0.37) * gt.sigma;
            let t = 1e-3 * gt.sigma;
            let d = |t: f64| (w(h + t) - w(h - t)) / (2.0 * t);
            let want = (4.0 * d(0.5 * t) - d(t)) / 3.0;
            let got = gt.load_profile_closed_form_slope(h, r, half, b).expect("closed form");
            worst = worst.max(((got - want) / want).abs());
        }
        eprintln!("closed-form slope vs differences of the load: {worst:e}");
        // Measured 1.6e-10: the spline of F_2 against the derivative of the spline of F_3.
        assert!(worst < 5e-10, "{worst}");
    }

    #[test]
    fn teodorescu_fits_agree_within_their_stated_accuracy() {
        // Thesis / Teodorescu: fits good to about 3 % for lambda <= 1.5 (absolute
        // 3 % of F(0) near the upper end where F is small).
        for i in 0..=15 {
            let l = 0.1 * i as f64;
            assert!((teodorescu_f_5_2(l) - f_5_2(l)).abs() < 0.03 * f_5_2(0.0), "F_5/2 at {l}");
            assert!((teodorescu_f_2(l) - f_2(l)).abs() < 0.03 * f_2(0.0), "F_2 at {l}");
        }
        // Outside the range the option falls back to the exact function.
        assert_eq!(StatFunctions::Teodorescu.f_5_2(3.0), f_5_2(3.0));
    }

    #[test]
    fn statistical_functions_decrease_monotonically() {
        // dF_n/dlambda = -n F_(n-1) < 0.
        let mut prev = (f64::INFINITY, f64::INFINITY);
        for i in 0..400 {
            let l = -5.0 + 0.03 * i as f64;
            let cur = (f_5_2(l), f_2(l));
            assert!(cur.0 < prev.0 && cur.1 < prev.1, "not decreasing at {l}");
            assert!(cur.0 > 0.0 && cur.1 > 0.0);
            prev = cur;
        }
    }

    #[test]
    fn profile_load_tends_to_uniform_for_a_flat_face() {
        // A huge radius makes the face flat: the profile integral equals the uniform load.
        let gt = GreenwoodTripp::e6_skirt();
        let (h, half, b) = (3e-6, 0.01, 0.058);
        let flat = gt.load_profile(h, 1e9, half, b);
        let uni = gt.load_uniform(h, 2.0 * half * b);
        assert!(((flat - uni) / uni).abs() < 1e-6, "{flat} vs {uni}");
    }

    #[test]
    fn profile_load_of_a_narrow_band_matches_the_asymptotic_integral() {
        // For a face much longer than the contact band:
        // int F_5/2(l_m + x^2/(2 R sigma)) dx over R -> the same integral by Simpson in x.
        let gt = GreenwoodTripp::e6_skirt();
        let (h, r) = (1e-6, 0.5);
        let got = gt.load_profile(h, r, 1.0, 1.0) / gt.load_coefficient();
        let m = 20_000;
        let xe = (2.0 * r * gt.sigma * 12.0).sqrt();
        let dx = xe / m as f64;
        let g = |x: f64| f_n_quadrature(2.5, h / gt.sigma + x * x / (2.0 * r * gt.sigma));
        let mut s = g(0.0) + g(xe);
        for i in 1..m {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * g(dx * i as f64);
        }
        let want = 2.0 * s * dx / 3.0;
        assert!(((got - want) / want).abs() < 1e-8, "{got} vs {want}");
    }

    #[test]
    fn film_below_zero_gives_finite_growing_load() {
        let gt = GreenwoodTripp::e6_skirt();
        let w0 = gt.load_uniform(0.0, 1e-3);
        let w1 = gt.load_uniform(-5e-6, 1e-3);
        let w2 = gt.load_uniform(-50e-6, 1e-3);
        assert!(w2.is_finite() && w2 > w1 && w1 > w0);
    }

    #[test]
    fn deep_interference_matches_the_moment_series() {
        // For lambda -> -inf, F_n(lambda) = E[(a + s)^n], a = -lambda, s standard normal:
        // binomial series with the Gaussian moments E s^2 = 1, E s^4 = 3, E s^6 = 15,
        // a^n (1 + C(n,2)/a^2 + 3 C(n,4)/a^4 + 15 C(n,6)/a^6); the next term is below 1e-11 at a = 20.
        let n: f64 = 2.5;
        let c = |k: i32| (0..k).fold(1.0, |acc, j| acc * (n - j as f64) / (j + 1) as f64);
        for a in [20.0f64, 50.0, 100.0] {
            let series = a.powf(n) * (1.0 + c(2) / a.powi(2) + 3.0 * c(4) / a.powi(4) + 15.0 * c(6) / a.powi(6));
            let got = f_5_2(-a);
            assert!(((got - series) / series).abs() < 1e-10, "lambda {}: {got} vs {series}", -a);
        }
        // Continuity where the quadrature switches variable and the spline ends (lambda = -10):
        // the quadrature in s just below against the spline / the u-quadrature just above.
        let (below, above) = (f_n_quadrature(2.5, -10.0 - 1e-12), f_n_quadrature(2.5, -10.0));
        assert!(((below - above) / above).abs() < 1e-10, "{below} vs {above}");
        assert!(((f_5_2(-10.0 - 1e-12) - f_5_2(-9.999_999)) / above).abs() < 1e-6);
    }

    #[test]
    fn asperity_pressure_is_the_load_per_unit_area_and_vanishes_beyond_the_cut() {
        // p_a(0) = K E* F_5/2(0), F_5/2(0) = 2^(3/4) Gamma(7/4) / sqrt(2 pi) (closed form
        // of F_n(0), Gamma(7/4) = 0.919062526848883); and p_a(h) = W_a(h, A = 1) of eq. 4.44.
        let gt = GreenwoodTripp { sigma: 0.5e-6, ..GreenwoodTripp::e6_skirt() };
        let f0 = 2f64.powf(0.75) * 0.919_062_526_848_883 / (2.0 * std::f64::consts::PI).sqrt();
        let k = 8.0 * std::f64::consts::SQRT_2 / 15.0 * std::f64::consts::PI * 0.055f64.powi(2) * 1e-3f64.sqrt() * gt.e_star;
        assert!(((gt.pressure(0.0) - k * f0) / (k * f0)).abs() < 1e-12, "{}", gt.pressure(0.0));
        for h in [-20e-6, -1e-6, 0.3e-6, 1.7e-6, 3.9e-6] {
            assert_eq!(gt.pressure(h), gt.load_uniform(h, 1.0));
        }
        // Exactly zero beyond 8 sigma, and the value just inside is below 1e-16 of p_a(0).
        assert_eq!(gt.pressure(8.0001 * gt.sigma), 0.0);
        assert!(gt.pressure(7.9999 * gt.sigma) < 1e-16 * gt.pressure(0.0));
        assert_eq!(gt.pressure(f64::NAN), 0.0);
    }

    #[test]
    fn journal_radial_force_matches_simpson_over_the_whole_circle() {
        // Independent reference: composite Simpson of p_a(c (1 + eps cos t)) cos t over the
        // full circle [0, 2 pi] (no arc cut, no Gauss rule), 200 000 intervals.
        let gt = GreenwoodTripp { sigma: 0.5e-6, ..GreenwoodTripp::e6_skirt() };
        let (r, l, c) = (0.03, 0.04, 30e-6);
        for eps in [0.9, 0.97, 1.0, 1.05, 1.2] {
            let m = 200_000;
            let dt = 2.0 * std::f64::consts::PI / m as f64;
            let g = |t: f64| gt.pressure(c * (1.0 + eps * t.cos())) * t.cos();
            let mut sum = g(0.0) + g(2.0 * std::f64::consts::PI);
            for i in 1..m {
                sum += if i % 2 == 1 { 4.0 } else { 2.0 } * g(dt * i as f64);
            }
            let want = r * l * sum * dt / 3.0;
            let got = gt.journal_radial_force(r, l, c, eps);
            assert!(((got - want) / want).abs() < 1e-6, "eps {eps}: {got} vs {want}");
            assert!(got < 0.0, "the asperities push the journal towards the centre");
        }
        // Film everywhere thicker than 8 sigma (c (1 - eps) = 3 um = 6 sigma would touch; 0.8 gives 12 sigma).
        assert_eq!(gt.journal_radial_force(r, l, c, 0.8), 0.0);
        assert_eq!(gt.journal_radial_force(r, l, c, 0.0), 0.0);
    }

    #[test]
    fn composite_modulus_of_e6_pair() {
        // 1/E* = 0.91/200e9 + (1-0.1089)/70e9 = 1.7280e-11 /Pa -> E* = 57.87 GPa.
        let e = composite_modulus(200e9, 0.3, 70e9, 0.33);
        assert!((e - 1.0 / (0.91 / 200e9 + 0.8911 / 70e9)).abs() < 1.0);
        assert!((e / 1e9 - 57.87).abs() < 0.01, "{e}");
    }
}
