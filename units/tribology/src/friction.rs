//! Friction of a lubricated line contact (thesis sec. 4.4 and the flow chart of
//! Fig. 5.21; docs/model.md section 6).
//!
//! - Viscous shear on the face, Couette term `tau_N = eta u / h(x)` (thesis eq.
//!   4.53). Where `tau_N > tau0` (Eyring stress, 2 MPa) the lubricant is
//!   non-Newtonian and `tau = tau0 asinh(tau_N / tau0)` (eq. 4.54 with the Eyring
//!   law). The switch is applied point by point over the face, so the integrated
//!   force stays continuous. Behind the rupture point the film is cavitated and
//!   only the oil streamers shear: fraction `theta = min(1, h_e / h)` (flow
//!   continuity of the Couette flux, Jakobsson-Floberg).
//!   The Poiseuille (pressure-gradient) part of the shear is not included (as in the thesis).
//! - Boundary friction `F_b = tau0 A_a + varsigma W_a` (thesis eq. 4.51) with the
//!   Greenwood-Tripp asperity area and load; the units add it when `lambda < 3`.
//!
//! Must never: return a non-finite force, or a sign other than that of `u`
//! (forces here are magnitudes along the sliding direction; units apply the sign).

use crate::quadrature::gl16;
use crate::reynolds::LineContactSolution;
use e6_data::admissibility::Inadmissible;
use std::f64::consts::PI;

/// Shear law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
pub enum ShearModel {
    /// Newtonian everywhere.
    Newtonian,
    /// Thesis flow chart: Newtonian below the Eyring stress, Eyring above (default).
    #[default]
    EyringSwitch,
}

/// Viscous friction force per unit width \[N/m\] (magnitude) on a face spanning
/// `[-half_len, half_len]` around the minimum film of the solved contact `sol`,
/// with Eyring stress `tau0` \[Pa\].
pub fn shear_force_per_width(model: ShearModel, sol: &LineContactSolution, half_len: f64, tau0: f64) -> f64 {
    let (eta, u, h_m, a) = (sol.viscosity, sol.speed, sol.h_m, sol.length_scale);
    if !(h_m > 0.0) || !(a > 0.0) || u == 0.0 || !(eta > 0.0) {
        return 0.0;
    }
    let ga = -(half_len / a).atan();
    let gb = -ga;
    let ge = (sol.phi_e - PI / 2.0).clamp(-PI / 2.0, PI / 2.0);
    let cos2e = ge.cos().powi(2);
    // Cavitated fraction theta(gamma) = min(1, h_e/h) = min(1, cos^2 gamma / cos^2 gamma_e) behind x_e.
    let theta = |g: f64| if g <= ge { 1.0 } else { (g.cos().powi(2) / cos2e.max(1e-300)).min(1.0) };
    let tau_n0 = eta * u / h_m; // Newtonian stress at the minimum film
    let eyring = model == ShearModel::EyringSwitch && tau_n0 > tau0;
    // Stress times dx: tau(h) * a sec^2 gamma d gamma, with h = h_m sec^2 gamma.
    let integrand = |g: f64| {
        let c2 = g.cos().powi(2);
        let tau_n = tau_n0 * c2;
        let tau = if eyring && tau_n > tau0 { tau0 * (tau_n / tau0).asinh() } else { tau_n };
        theta(g) * tau * a / c2
    };
    if !eyring {
        // Closed form: full film int tau_N dx = eta u a / h_m (gamma_2 - gamma_1);
        // cavitated int tau_N theta dx = eta u a / (h_m cos^2 gamma_e) int cos^2 over the
        // part with h > h_e (|gamma| > |gamma_e|).
        let full_end = ge.min(gb).max(ga);
        let mut f = tau_n0 * a * (full_end - ga);
        if ge < gb {
            // gamma in (ge, gb): theta = min(1, cos^2 g / cos^2 ge); = 1 where |g| <= |ge| (only if ge < 0).
            let g1 = if ge < 0.0 { (-ge).min(gb) } else { ge };
            f += tau_n0 * a * (g1 - ge).max(0.0);
            let int_cos2 = |x: f64| x / 2.0 + (2.0 * x).sin() / 4.0;
            f += tau_n0 * a / cos2e.max(1e-300) * (int_cos2(gb) - int_cos2(g1));
        }
        return f.max(0.0);
    }
    // Eyring somewhere: piecewise Gauss-Legendre between the break points.
    let gs = (tau0 / tau_n0).sqrt().acos(); // tau_N = tau0 at |gamma| = gs
    let mut br = vec![ga, gb, -gs, gs, ge, -ge];
    br.retain(|g| *g >= ga && *g <= gb);
    br.sort_by(|x, y| x.total_cmp(y));
    let (xg, wg) = gl16();
    let mut total = 0.0;
    for win in br.windows(2) {
        let (lo, hi) = (win[0], win[1]);
        if hi <= lo {
            continue;
        }
        for p in 0..2 {
            let l = lo + (hi - lo) * p as f64 / 2.0;
            let hh = (hi - lo) / 4.0;
            let m = l + hh;
            for k in 0..xg.len() {
                total += wg[k] * hh * integrand(m + hh * xg[k]);
            }
        }
    }
    total.max(0.0)
}

/// Boundary friction data (thesis eq. 4.51).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BoundaryFriction {
    /// Eyring shear stress tau0 \[Pa\] (2 MPa).
    pub tau0: f64,
    /// Pressure coefficient of the boundary shear strength varsigma \[-\] (0.17).
    pub varsigma: f64,
}

impl BoundaryFriction {
    /// Check the data: `tau0` positive and finite, `varsigma` >= 0.
    pub fn validate(&self) -> Result<(), Inadmissible> {
        if !(self.tau0 > 0.0 && self.tau0.is_finite()) {
            return Err(Inadmissible::new("tau0", self.tau0, "must be positive and finite"));
        }
        if !(self.varsigma >= 0.0) {
            return Err(Inadmissible::new("varsigma", self.varsigma, "must be >= 0"));
        }
        Ok(())
    }
}

impl Default for BoundaryFriction {
    fn default() -> Self {
        BoundaryFriction { tau0: 2e6, varsigma: 0.17 }
    }
}

/// Boundary friction magnitude \[N\] `tau0 A_a + varsigma W_a` for asperity area
/// `a_a` \[m^2\] and asperity load `w_a` \[N\].
pub fn boundary_friction(b: &BoundaryFriction, a_a: f64, w_a: f64) -> f64 {
    (b.tau0 * a_a + b.varsigma * w_a).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_friction_validate_refuses_zero_tau0_and_negative_varsigma() {
        assert!(BoundaryFriction::default().validate().is_ok());
        assert_eq!(BoundaryFriction { tau0: 0.0, ..Default::default() }.validate().unwrap_err().parameter, "tau0");
        assert_eq!(BoundaryFriction { varsigma: -0.1, ..Default::default() }.validate().unwrap_err().parameter, "varsigma");
        assert_eq!(BoundaryFriction { varsigma: f64::NAN, ..Default::default() }.validate().unwrap_err().parameter, "varsigma");
    }
    use crate::reynolds::LineContact;

    /// Independent value: Simpson in x of theta(x) * tau(h(x)).
    fn simpson_shear(sol: &LineContactSolution, r: f64, half: f64, tau0: f64, eyring: bool) -> f64 {
        let n = 200_000;
        let dx = 2.0 * half / n as f64;
        let he = sol.h_rupture;
        let g = |x: f64| {
            let h = sol.h_m + x * x / (2.0 * r);
            let theta = if x <= sol.x_rupture { 1.0 } else { (he / h).min(1.0) };
            let tn = sol.viscosity * sol.speed / h;
            theta * if eyring && tn > tau0 { tau0 * (tn / tau0).asinh() } else { tn }
        };
        let mut s = g(-half) + g(half);
        for i in 1..n {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * g(-half + dx * i as f64);
        }
        s * dx / 3.0
    }

    #[test]
    fn newtonian_shear_matches_direct_integration() {
        let r = 0.5;
        for &v in &[0.0, -1e-2, 5e-3] {
            let sol = LineContact { radius: r }.solve(0.01, 10.0, 10e-6, v);
            let got = shear_force_per_width(ShearModel::Newtonian, &sol, 0.01, 2e6);
            let want = simpson_shear(&sol, r, 0.01, 2e6, false);
            assert!(((got - want) / want).abs() < 1e-6, "v {v}: {got} vs {want}");
        }
    }

    #[test]
    fn eyring_shear_matches_direct_integration_and_is_below_newtonian() {
        // Ring-like contact with a thin film: tau_N = 0.01 * 15 / 0.02e-6 = 7.5 MPa > tau0.
        let r = 0.01;
        let sol = LineContact { radius: r }.solve(0.01, 15.0, 0.02e-6, 0.0);
        let got = shear_force_per_width(ShearModel::EyringSwitch, &sol, 1.5e-3, 2e6);
        let want = simpson_shear(&sol, r, 1.5e-3, 2e6, true);
        // The flow-chart switch makes the stress jump (tau0 asinh(1) -> tau0) at two
        // points: Simpson's error there is O(dx * jump) ~ 3e-5 relative.
        assert!(((got - want) / want).abs() < 5e-5, "{got} vs {want}");
        let newt = shear_force_per_width(ShearModel::Newtonian, &sol, 1.5e-3, 2e6);
        assert!(got < newt, "{got} vs newtonian {newt}");
    }

    #[test]
    fn full_film_newtonian_shear_is_the_closed_form() {
        // Pure squeeze (no rupture): int eta u/h dx over [-L, L] = 2 eta u sqrt(2R/h) atan(L/sqrt(2Rh)).
        let (r, h, l) = (0.5, 10e-6, 0.01);
        let mut sol = LineContact { radius: r }.solve(0.01, 0.0, h, -1e-3);
        sol.speed = 1.0; // shear with the same film and a unit sliding speed
        let want = 2.0 * 0.01 * (2.0 * r / h).sqrt() * (l / (2.0 * r * h).sqrt()).atan();
        let got = shear_force_per_width(ShearModel::Newtonian, &sol, l, 2e6);
        assert!(((got - want) / want).abs() < 1e-12, "{got} vs {want}");
    }

    #[test]
    fn boundary_friction_is_the_thesis_sum() {
        // eq. 4.51 by hand: 2e6 * 1e-6 + 0.17 * 100 = 19 N.
        assert!((boundary_friction(&BoundaryFriction::default(), 1e-6, 100.0) - 19.0).abs() < 1e-12);
    }
}
