//! Analytic partial derivatives of the four normal forces of the skirt model
//! (the Jacobian the master's interface coupling asks for at every macro step).
//!
//! Structure used: each point's normal force `F = b W'(h_eff, hdot_eff, |u|, eta)
//! + W_a(h)` depends only on its own film `h`, its own squeeze velocity `dh/dt`,
//! on `u` and (through the viscosity) on `s`. The films are `h = c -+ e` of one
//! edge, so the 4x6 Jacobian has 16 structural zeros and each non-zero entry is
//! one of the four per-point partials of [`PointPartials`].
//!
//! **Hydrodynamic load** (closed form of [`tribology::reynolds`], module docs there):
//!
//! `W' = A + Q K(phi_e)`, `A = 3 eta |u| R sin^2(phi_e) / h`, `Q = q0 hdot`,
//! `q0 = -12 eta (2R)^(3/2) h^(-3/2)`, `K' = sin^2(phi)/4`,
//!
//! with the rupture angle `phi_e(S)` defined implicitly by `N(phi_e, S) = 0`,
//! `N = sin^2 I2 - I4 - S (sin^6/4 - sin cos I4)` (= `phi^5 g`) and
//! `S = 2 (hdot/|u|) sqrt(2R/h)`. Implicit function theorem:
//!
//! `dphi_e/dS = -N_S / N_phi`, `N_S = -(sin^6/4 - sin cos I4)`,
//! `N_phi = 2 sin cos I2 - S (sin^5 cos / 2 - cos(2 phi) I4)`
//!
//! (the `sin^4` terms of `d(sin^2 I2)/dphi` and `dI4/dphi` cancel). With
//! `dW/dS = (6 eta |u| R sin cos / h + Q sin^2/4) dphi_e/dS`:
//!
//! - `dW/dh    = -A/h - 3/2 Q K / h - dW/dS S / (2h)`,
//! - `dW/dhdot = q0 K + dW/dS 2 sqrt(2R/h) / |u|`,
//! - `dW/d|u|  = A/|u| - dW/dS S / |u|`,
//! - `dW/deta  = W/eta` (`W'` is linear in `eta`; `S` and `phi_e` do not involve it).
//!
//! Pure approach (`u = 0` or `|S| >= 1e10`): `W = q0 hdot pi/8`, so
//! `dW/dh = -3/2 W/h`, `dW/dhdot = q0 pi/8`, `dW/d|u| = 0`. Where the load is
//! zero (separation, cavitated film) all partials are zero.
//!
//! The film enters through the softplus floor of
//! [`tribology::reynolds::effective_film`]: `h_eff(h)`, `hdot_eff = hdot h_eff'(h)`,
//! hence `dF/dh = b (W_h h_eff' + W_hdot hdot h_eff'')` and `dF/dhdot = b W_hdot h_eff'`.
//!
//! **Asperity load** (exact statistical functions): for the profile model the
//! load is the closed form `C b sqrt(2 R sigma) (5 pi/16) F_3(lambda_m)` and
//! `dF_3/dlambda = -3 F_2`, so `dW_a/dh = -C b sqrt(2 R sigma) (15 pi/16) F_2(lambda_m) / sigma`
//! ([`tribology::greenwood_tripp::GreenwoodTripp::load_profile_closed_form_slope`],
//! one table evaluation). Where the face cuts the band (films below -76 um) the
//! load is the 64-point quadrature and so is its slope:
//! `dW_a/dh = -(5/2) / sigma * C b 2 int_0^x_end F_3/2(lambda(x)) dx + C b 2 F_5/2(12) dx_end/dh`
//! on the graded Gauss-Legendre rule of
//! [`tribology::greenwood_tripp::GreenwoodTripp::load_profile`] (cut at
//! `lambda = 12`, `x_end = min(sqrt(2 R sigma (12 - lambda_m)), L/2)`). For the
//! uniform model `dW_a/dh = C A F_5/2'(lambda) / sigma`. With the Teodorescu fits
//! (polynomial below `lambda = 1.5`, exact above: a jump there) the slope is a
//! central difference of the asperity load alone (step `1e-6 sigma`).
//!
//! Accuracy: the formulas are exact derivatives of the closed-form solution; they
//! differ from a derivative of the computed forces only by the root tolerance of
//! `phi_e` (1e-14), by the difference between the derivative of the Hermite spline
//! of `F_3` and the spline of `F_2` (2e-10 relative, tested in tribology), and,
//! where the face cuts the band, by the quadrature error. The hydrodynamic
//! partials reuse the solve's `phi_trig(phi_e)` (`HydroState::trig_e`). The tests check them against
//! Richardson-extrapolated central differences of the full evaluation to 1e-7.
//!
//! Must never: panic, or return a non-finite value for finite inputs.

use super::{effective_film_slope, hydro_solution, SkirtInputs, SkirtParams};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use tribology::greenwood_tripp::{f_3_2, f_5_2, AsperityModel, GreenwoodTripp, StatFunctions, PROFILE_LAMBDA_CUT};
use tribology::reynolds::{LineContactSolution, PhiTrig, S_LIMIT};

/// What the hydrodynamic partials need from one line-contact solution
/// (a serializable copy of the relevant [`LineContactSolution`] fields).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HydroState {
    /// Rupture angle `phi_e` \[rad\].
    pub phi_e: f64,
    /// Film used by the solution (the effective film) \[m\].
    pub h_m: f64,
    /// Squeeze velocity used (of the effective film) \[m/s\].
    pub squeeze_velocity: f64,
    /// `|u|` \[m/s\].
    pub speed: f64,
    /// Viscosity \[Pa s\].
    pub viscosity: f64,
    /// Load per unit width W' \[N/m\].
    pub load_per_width: f64,
    /// Squeeze number S.
    pub squeeze_number: f64,
    /// `sin`, `cos`, `I2`, `I4`, `K` of `phi_e` from the solve (zero where it
    /// solved no rupture: the partials then do not use them).
    pub trig_e: PhiTrig,
}

impl From<&LineContactSolution> for HydroState {
    fn from(s: &LineContactSolution) -> Self {
        HydroState {
            phi_e: s.phi_e,
            h_m: s.h_m,
            squeeze_velocity: s.squeeze_velocity,
            speed: s.speed,
            viscosity: s.viscosity,
            load_per_width: s.load_per_width,
            squeeze_number: s.squeeze_number,
            trig_e: s.trig_e,
        }
    }
}

/// Partial derivatives of the hydrodynamic load per width `W'(h_m, hdot, |u|, eta)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadPartials {
    /// `dW'/dh_m` \[N/m^2\].
    pub d_h_m: f64,
    /// `dW'/dhdot` \[N s/m^2\].
    pub d_squeeze_velocity: f64,
    /// `dW'/d|u|` \[N s/m^2\].
    pub d_speed: f64,
    /// `dW'/deta` \[N/(m Pa s)\].
    pub d_viscosity: f64,
}

/// Analytic partials of the line-contact load (module docs) at a solved state,
/// for profile radius `radius` \[m\].
pub fn load_partials(radius: f64, st: &HydroState) -> LoadPartials {
    let (eta, uu, h, v, r) = (st.viscosity, st.speed, st.h_m, st.squeeze_velocity, radius);
    if !(st.load_per_width > 0.0) || !(h > 0.0) || !(eta > 0.0) {
        return LoadPartials::default();
    }
    let w = st.load_per_width;
    // (2R/h)^(3/2) as q sqrt(q), as the solve computes it.
    let ratio = 2.0 * r / h;
    let root = ratio.sqrt();
    let q0 = -12.0 * eta * (ratio * root);
    if uu == 0.0 || !(st.squeeze_number.abs() < S_LIMIT) {
        // Full-film pure approach: W' = q0 hdot pi/8.
        return LoadPartials { d_h_m: -1.5 * w / h, d_squeeze_velocity: q0 * PI / 8.0, d_speed: 0.0, d_viscosity: w / eta };
    }
    // The solve's phi_trig(phi_e), bit for bit (a sliding solution with |S| < S_LIMIT has it).
    let (s, t) = (st.squeeze_number, st.trig_e);
    let (sn, cs) = (t.sin, t.cos);
    let a = 3.0 * eta * uu * r * sn * sn / h;
    let q = q0 * v;
    let k = t.k;
    let sn2 = sn * sn;
    let sn4 = sn2 * sn2;
    let n_s = -(sn4 * sn2 / 4.0 - sn * cs * t.i4);
    let n_phi = 2.0 * sn * cs * t.i2 - s * (0.5 * sn4 * sn * cs - (cs - sn) * (cs + sn) * t.i4);
    let dphi_ds = if n_phi != 0.0 { -n_s / n_phi } else { 0.0 };
    let dw_ds = (6.0 * eta * uu * r * sn * cs / h + q * sn * sn / 4.0) * dphi_ds;
    LoadPartials {
        d_h_m: -a / h - 1.5 * q * k / h - dw_ds * s / (2.0 * h),
        d_squeeze_velocity: q0 * k + dw_ds * 2.0 * root / uu,
        d_speed: a / uu - dw_ds * s / uu,
        d_viscosity: w / eta,
    }
}

/// `d^2 h_eff / dh^2` of [`tribology::reynolds::effective_film`] (derivative of the logistic slope).
pub fn effective_film_curvature(h: f64, h_floor: f64) -> f64 {
    let z = (h - h_floor) / (0.5 * h_floor);
    if !(-700.0..=40.0).contains(&z) {
        return 0.0; // h_eff = h exactly (z > 40), or the slope is clamped (z < -700)
    }
    let sig = 1.0 / (1.0 + (-z).exp());
    let sig_neg = 1.0 / (1.0 + z.exp());
    2.0 / h_floor * sig * sig_neg
}

/// `dF_5/2 / dlambda` of the exact functions: `-5/2 F_3/2`.
fn f_5_2_slope(lambda: f64) -> f64 {
    -2.5 * f_3_2(lambda)
}

/// `dW_a/dh` \[N/m\] of [`GreenwoodTripp::load_profile_or_uniform_closed_form`] (module docs).
pub fn asperity_load_slope(gt: &GreenwoodTripp, model: AsperityModel, h_m: f64, radius: f64, half_len: f64, width: f64) -> f64 {
    if gt.functions == StatFunctions::Teodorescu {
        let d = 1e-6 * gt.sigma;
        let w = |h: f64| gt.load_profile_or_uniform_closed_form(model, h, radius, half_len, width);
        return (w(h_m + d) - w(h_m - d)) / (2.0 * d);
    }
    let c = gt.load_coefficient();
    match model {
        AsperityModel::Uniform => c * 2.0 * half_len * width * f_5_2_slope(gt.lambda(h_m)) / gt.sigma,
        AsperityModel::Profile => {
            if let Some(slope) = gt.load_profile_closed_form_slope(h_m, radius, half_len, width) {
                return slope;
            }
            // The face cuts the band (deep interference): the quadrature's slope.
            let l_m = gt.lambda(h_m);
            if !(l_m < PROFILE_LAMBDA_CUT) {
                return 0.0;
            }
            let x_cut = (2.0 * radius * gt.sigma * (PROFILE_LAMBDA_CUT - l_m)).sqrt();
            // The same rule as the load: d/dh under the integral (dlambda/dh = 1/sigma) ...
            let mut slope = c * width * gt.profile_integral(f_5_2_slope, h_m, radius, half_len) / gt.sigma;
            if x_cut < half_len && x_cut > 0.0 {
                // ... plus the moving cut: d x_end/dh = -R / x_end.
                slope += c * width * 2.0 * f_5_2(PROFILE_LAMBDA_CUT) * (-radius / x_cut);
            }
            slope
        }
    }
}

/// Partials of one point's normal force `F(h, dh/dt, u, eta)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PointPartials {
    /// `dF/dh` \[N/m\].
    pub d_h: f64,
    /// `dF/d(dh/dt)` \[N s/m\].
    pub d_dh_dt: f64,
    /// `dF/du` \[N s/m\] (0 at `u = 0`, where `F` is even in `u`).
    pub d_u: f64,
    /// `dF/deta` \[N/(Pa s)\].
    pub d_eta: f64,
    /// `dW_a/dh` of the asperity part alone \[N/m\].
    pub asperity_d_h: f64,
}

/// Partials of the normal force at one point of film `h`, squeeze `dh_dt`,
/// sliding speed `u`, from the solved hydrodynamic state `st` of that point.
pub fn point_partials(p: &SkirtParams, st: &HydroState, u: f64, h: f64, dh_dt: f64) -> PointPartials {
    let lp = load_partials(p.radius, st);
    let slope = effective_film_slope(h, p.h_floor);
    let curv = effective_film_curvature(h, p.h_floor);
    let wa_h = asperity_load_slope(&p.gt, p.asperity_model, h, p.radius, 0.5 * p.length, p.width);
    let sgn = if u > 0.0 {
        1.0
    } else if u < 0.0 {
        -1.0
    } else {
        0.0
    };
    let b = p.width;
    PointPartials {
        d_h: b * (lp.d_h_m * slope + lp.d_squeeze_velocity * dh_dt * curv) + wa_h,
        d_dh_dt: b * lp.d_squeeze_velocity * slope,
        d_u: b * lp.d_speed * sgn,
        d_eta: b * lp.d_viscosity,
        asperity_d_h: wa_h,
    }
}

/// Jacobian of the normal forces and of the total asperity load with respect to
/// the inputs, columns in the order `e_top, e_bot, de_top, de_bot, u, s`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SkirtJacobian {
    /// `d f_k / d x_j`, rows tt, ta, bt, ba.
    pub normal_force: [[f64; 6]; 4],
    /// `d asperity_load / d x_j`.
    pub asperity_load: [f64; 6],
}

/// The solved hydrodynamic states of the four points (tt, ta, bt, ba) at `i`,
/// bit-identical to those of [`super::evaluate_with_states`].
pub fn hydro_states(p: &SkirtParams, i: &SkirtInputs) -> [HydroState; 4] {
    let eta = p.vogel.viscosity(p.liner.at(i.s));
    let (h, hd) = super::films(p.clearance, i);
    [0, 1, 2, 3].map(|k| HydroState::from(&hydro_solution(p, eta, i.u, h[k], hd[k])))
}

/// `dT/ds` of the linear liner profile: the interior slope for `0 <= s <= stroke`
/// (one-sided at the ends, where the piston turns), 0 outside.
pub fn liner_temperature_slope(p: &SkirtParams, s: f64) -> f64 {
    let l = &p.liner;
    if s >= 0.0 && s <= l.stroke {
        (l.t_bdc - l.t_tdc) / l.stroke
    } else {
        0.0
    }
}

/// The analytic Jacobian at `i` (module docs). `states`: the points' solved
/// states at exactly these inputs if already known (from an evaluation), else
/// they are solved here (same values bit for bit).
pub fn jacobian(p: &SkirtParams, i: &SkirtInputs, states: Option<&[HydroState; 4]>) -> SkirtJacobian {
    let st = match states {
        Some(s) => *s,
        None => hydro_states(p, i),
    };
    let temperature = p.liner.at(i.s);
    let deta_ds = p.vogel.dviscosity_dt(temperature) * liner_temperature_slope(p, i.s);
    let (h, hd) = super::films(p.clearance, i);
    // dh_k/de = sign[k] on column edge[k]; d(dh_k/dt)/d(de) = sign[k] on column 2 + edge[k].
    let sign = [-1.0, 1.0, -1.0, 1.0];
    let edge = [0, 0, 1, 1];
    let mut j = SkirtJacobian::default();
    for k in 0..4 {
        let pp = point_partials(p, &st[k], i.u, h[k], hd[k]);
        let row = &mut j.normal_force[k];
        row[edge[k]] = sign[k] * pp.d_h;
        row[2 + edge[k]] = sign[k] * pp.d_dh_dt;
        row[4] = pp.d_u;
        row[5] = pp.d_eta * deta_ds;
        j.asperity_load[edge[k]] += sign[k] * pp.asperity_d_h;
    }
    j
}

#[cfg(test)]
mod tests {
    use super::super::{contact, effective_film, evaluate, SkirtOutputs};
    use super::*;
    use tribology::reynolds::LineContact;

    /// Independent value for all tests here: Richardson-extrapolated central
    /// difference `(4 D(t/2) - D(t)) / 3` (truncation error O(t^4)) of `f`.
    fn richardson(f: impl Fn(f64) -> f64, x: f64, t: f64) -> f64 {
        let d = |t: f64| (f(x + t) - f(x - t)) / (2.0 * t);
        (4.0 * d(0.5 * t) - d(t)) / 3.0
    }

    fn close(got: f64, want: f64, rel: f64, abs: f64) -> bool {
        (got - want).abs() <= rel * want.abs() + abs
    }

    #[test]
    fn line_contact_load_partials_match_differences_of_the_solution() {
        // Reference: differences of tribology's LineContact::solve in each argument.
        let r = 0.5;
        let c = LineContact { radius: r };
        let w = |eta: f64, u: f64, h: f64, v: f64| c.solve(eta, u, h, v).load_per_width;
        // (eta, u, h, hdot): sliding, approach, separation, squeeze dominated, nearly separated.
        for &(eta, u, h, v) in &[(0.01, 10.0, 10e-6, 0.0), (0.01, 10.0, 10e-6, -2e-3), (0.008, -6.0, 4e-6, 3e-3), (0.01, 0.05, 8e-6, -0.02), (0.01, 2.0, 20e-6, 0.05), (0.01, 9.0, 1e-7, -1e-4)] {
            let st = HydroState::from(&c.solve(eta, u, h, v));
            let lp = load_partials(r, &st);
            let uu = u.abs();
            let sv = 1e-3 * (v.abs() + 1e-2 * uu * (h / r).sqrt());
            let want = [
                richardson(|x| w(eta, u, x, v), h, 1e-3 * h),
                richardson(|x| w(eta, u, h, x), v, sv),
                richardson(|x| w(eta, x, h, v), uu, 1e-3 * uu),
                richardson(|x| w(x, u, h, v), eta, 1e-3 * eta),
            ];
            let got = [lp.d_h_m, lp.d_squeeze_velocity, lp.d_speed, lp.d_viscosity];
            for k in 0..4 {
                assert!(close(got[k], want[k], 1e-7, 1e-9 * got.iter().map(|g| g.abs()).fold(0.0, f64::max)), "u {u} h {h} v {v} partial {k}: {} vs {}", got[k], want[k]);
            }
        }
        // Pure approach (u = 0): W' = 3 sqrt2 pi eta R^1.5 (-hdot) / h^1.5 (Hamrock ch. 14),
        // so dW'/dh = -1.5 W'/h and dW'/dhdot = W'/hdot exactly.
        let st = HydroState::from(&c.solve(0.01, 0.0, 5e-6, -1e-3));
        let lp = load_partials(r, &st);
        assert!(close(lp.d_h_m, -1.5 * st.load_per_width / 5e-6, 1e-14, 0.0));
        assert!(close(lp.d_squeeze_velocity, st.load_per_width / -1e-3, 1e-12, 0.0));
        assert_eq!(lp.d_speed, 0.0);
        // Separation without sliding carries nothing: all partials zero.
        assert_eq!(load_partials(r, &HydroState::from(&c.solve(0.01, 0.0, 5e-6, 1e-3))), LoadPartials::default());
    }

    #[test]
    fn effective_film_curvature_is_the_slope_derivative() {
        // Reference: central difference of tribology's effective_film_slope; 0 where h_eff = h.
        let f = 1e-7;
        for &h in &[-2e-7, 0.0, 5e-8, 1e-7, 3e-7, 1e-6] {
            let want = richardson(|x| effective_film_slope(x, f), h, 1e-10);
            assert!(close(effective_film_curvature(h, f), want, 1e-7, 1e-3), "h {h}: {} vs {want}", effective_film_curvature(h, f));
        }
        assert_eq!(effective_film_curvature(3e-6, f), 0.0);
        assert_eq!(effective_film(3e-6, f), 3e-6);
    }

    #[test]
    fn asperity_load_slope_matches_differences_of_the_load() {
        // Reference: difference of tribology's load_profile_or_uniform_closed_form (the load the
        // evaluation uses) in h, for films from
        // deep interference (lambda = -12, quadrature branch of F_n) to lambda = 11.
        let p = SkirtParams::default();
        let (r, half, b) = (p.radius, 0.5 * p.length, p.width);
        for model in [AsperityModel::Profile, AsperityModel::Uniform] {
            for &h in &[-24e-6, -5e-6, -0.3e-6, 0.0, 1e-6, 3.3e-6, 8e-6, 16e-6, 22e-6] {
                let got = asperity_load_slope(&p.gt, model, h, r, half, b);
                let want = richardson(|x| p.gt.load_profile_or_uniform_closed_form(model, x, r, half, b), h, 1e-3 * p.gt.sigma);
                assert!(close(got, want, 1e-7, 1e-30), "{model:?} h {h}: {got} vs {want}");
                assert!(got < 0.0, "the load falls as the film opens");
            }
            // Beyond the cut there is no load and no slope.
            assert_eq!(asperity_load_slope(&p.gt, AsperityModel::Profile, 30e-6, r, half, b), 0.0);
        }
        // Teodorescu fits: the slope is their own difference (smooth on either side of 1.5).
        let mut gt = p.gt;
        gt.functions = StatFunctions::Teodorescu;
        let want = richardson(|x| gt.load_uniform(x, 2.0 * half * b), 2e-6, 1e-3 * gt.sigma);
        assert!(close(asperity_load_slope(&gt, AsperityModel::Uniform, 2e-6, r, half, b), want, 1e-6, 0.0));
    }

    /// Inputs `[e_top, e_bot, de_top, de_bot, u, s]` as a SkirtInputs.
    fn inp(x: [f64; 6]) -> SkirtInputs {
        SkirtInputs { e_top: x[0], e_bot: x[1], de_top: x[2], de_bot: x[3], u: x[4], s: x[5] }
    }

    /// Richardson steps per input column.
    fn steps(x: &[f64; 6], p: &SkirtParams) -> [f64; 6] {
        [1e-9, 1e-9, 1e-3 * x[2].abs().max(1e-3), 1e-3 * x[3].abs().max(1e-3), 1e-3 * x[4].abs().max(1e-2), 1e-3 * p.liner.stroke]
    }

    /// An output: its name, its analytic Jacobian row, how to read it.
    type Row = (&'static str, [f64; 6], fn(&SkirtOutputs) -> f64);

    /// Checks the analytic Jacobian against differences of the full evaluation and
    /// returns the largest relative error among the well-conditioned entries.
    ///
    /// Tolerance per entry: `1e-7 |want| + 1e-11 |f(x)| / t`. The second term is
    /// the noise of the reference itself: the rupture angle is solved to 1e-14 rad,
    /// which moves a force by up to about 1e-12 of itself where the rupture is
    /// near the inlet or the film is nearly full (squeeze dominated); divided by
    /// the step it bounds the error of the difference. Entries where it exceeds
    /// `1e-8 |want|` are checked but not counted as well-conditioned.
    fn check_jacobian(p: &SkirtParams, x: [f64; 6], what: &str) -> f64 {
        let j = jacobian(p, &inp(x), None);
        let t = steps(&x, p);
        let o0 = evaluate(p, &inp(x));
        let mut worst: f64 = 0.0;
        let rows: [Row; 5] = [
            ("f_tt", j.normal_force[0], |o| o.contacts[0].normal_force),
            ("f_ta", j.normal_force[1], |o| o.contacts[1].normal_force),
            ("f_bt", j.normal_force[2], |o| o.contacts[2].normal_force),
            ("f_ba", j.normal_force[3], |o| o.contacts[3].normal_force),
            ("asperity_load", j.asperity_load, |o| o.asperity_load),
        ];
        for (name, row, f) in rows.iter() {
            for c in 0..6 {
                let want = richardson(
                    |v| {
                        let mut xx = x;
                        xx[c] = v;
                        f(&evaluate(p, &inp(xx)))
                    },
                    x[c],
                    t[c],
                );
                let err = (row[c] - want).abs();
                let noise = 1e-11 * f(&o0).abs() / t[c];
                assert!(err <= 1e-7 * want.abs() + noise, "{what}: d{name}/dx{c} = {} vs difference {want}", row[c]);
                if want != 0.0 && noise <= 1e-8 * want.abs() {
                    worst = worst.max(err / want.abs());
                }
            }
        }
        worst
    }

    #[test]
    fn jacobian_matches_differences_of_the_full_evaluation() {
        // Reference: Richardson differences of `evaluate` (all four points, friction,
        // everything) in each input, at operating points covering every regime.
        let p = SkirtParams::default();
        let cases: [(&str, [f64; 6]); 8] = [
            ("thin film with asperity contact (lambda 2 and 1.25)", [36e-6, -37.5e-6, 2e-3, -1e-3, 9.0, 0.04]),
            ("interference (h_tt = -2 um) and floor region", [42e-6, 39.7e-6, 1e-3, 5e-4, 11.0, 0.02]),
            ("thick film", [5e-6, -8e-6, 3e-3, -2e-3, 12.0, 0.07]),
            ("squeeze dominated, slow sliding", [20e-6, -25e-6, 0.02, -0.03, 0.05, 0.001]),
            ("negative u", [22e-6, -15e-6, -3e-3, 2e-3, -9.5, 0.09]),
            ("positive u, separating squeeze", [-30e-6, 30e-6, 0.05, -0.05, 6.0, 0.05]),
            ("centred, no squeeze", [0.0, 0.0, 0.0, 0.0, 10.0, 0.0556]),
            ("pure squeeze, u = 0", [25e-6, -20e-6, 4e-3, -2e-3, 0.0, 0.03]),
        ];
        let mut worst: f64 = 0.0;
        for (what, x) in cases {
            worst = worst.max(check_jacobian(&p, x, what));
        }
        eprintln!("worst relative error of the analytic Jacobian (well-conditioned entries): {worst:e}");
        assert!(worst < 1e-8, "{worst}");
        // The uniform asperity model and Newtonian shear take the same path for the forces.
        let mut q = SkirtParams { asperity_model: AsperityModel::Uniform, ..SkirtParams::default() };
        q.shear = tribology::friction::ShearModel::Newtonian;
        assert!(check_jacobian(&q, [36e-6, -37.5e-6, 2e-3, -1e-3, 9.0, 0.04], "uniform asperity model") < 1e-8);
    }

    #[test]
    fn jacobian_is_finite_over_extreme_inputs() {
        // Module contract (must never return a non-finite value): films from deep
        // interference to far open, squeeze and sliding from zero to extreme, s outside the stroke.
        let p = SkirtParams::default();
        for &e in &[-80e-6, -40e-6, -39.9e-6, 0.0, 39.95e-6, 41e-6, 80e-6] {
            for &de in &[-1.0, -1e-3, 0.0, 1e-9, 1.0] {
                for &u in &[-20.0, -1e-9, 0.0, 1e-300, 20.0] {
                    for &s in &[-0.01, 0.0, 0.05, 0.2] {
                        let j = jacobian(&p, &inp([e, -0.5 * e, de, -de, u, s]), None);
                        let all = j.normal_force.iter().flatten().chain(j.asperity_load.iter());
                        assert!(all.clone().all(|v| v.is_finite()), "e {e} de {de} u {u} s {s}: {j:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn structural_zeros_are_exact() {
        // Each force depends on its own edge only (physics module docs): the other
        // edge's columns are exactly zero, as in a difference of the evaluation.
        let p = SkirtParams::default();
        let j = jacobian(&p, &inp([36e-6, -37.5e-6, 2e-3, -1e-3, 9.0, 0.04]), None);
        for k in 0..4 {
            let other = if k < 2 { 1 } else { 0 };
            assert_eq!(j.normal_force[k][other], 0.0);
            assert_eq!(j.normal_force[k][2 + other], 0.0);
            assert!(j.normal_force[k][1 - other] != 0.0 && j.normal_force[k][3 - other] != 0.0);
        }
        // Thinning a film stiffens its contact: d f_tt / d e_top > 0, d f_ta / d e_top < 0.
        assert!(j.normal_force[0][0] > 0.0 && j.normal_force[1][0] < 0.0);
    }

    #[test]
    fn temperature_slope_is_the_linear_profile_inside_the_stroke() {
        // T(s) = t_tdc + (t_bdc - t_tdc) s / stroke on [0, stroke], constant outside
        // (tribology LinerTemperature::at): a forward difference at s = 0 and a central one inside.
        let p = SkirtParams::default();
        let slope = (p.liner.t_bdc - p.liner.t_tdc) / p.liner.stroke;
        assert_eq!(liner_temperature_slope(&p, 0.05), slope);
        assert!(close((p.liner.at(1e-6) - p.liner.at(0.0)) / 1e-6, liner_temperature_slope(&p, 0.0), 1e-9, 0.0));
        assert_eq!(liner_temperature_slope(&p, -0.01), 0.0);
        assert_eq!(liner_temperature_slope(&p, 0.2), 0.0);
    }

    #[test]
    fn states_of_the_evaluation_are_those_solved_for_the_jacobian() {
        // Cache safety: the states the evaluation hands over are bit-identical to
        // solving them afresh, so a cached Jacobian equals a recomputed one.
        let p = SkirtParams::default();
        let i = inp([36e-6, -37.5e-6, 2e-3, -1e-3, 9.0, 0.04]);
        let (o, st) = super::super::evaluate_with_states(&p, &i);
        assert_eq!(st, hydro_states(&p, &i));
        assert_eq!(jacobian(&p, &i, Some(&st)), jacobian(&p, &i, None));
        assert_eq!(o, evaluate(&p, &i));
    }

    #[test]
    fn skipping_the_contact_area_above_the_boundary_limit_changes_nothing() {
        // Reference: tribology's load_and_area_closed_form (load and area always computed) for
        // lambda from 0.5 to 11: the same normal force bit for bit, and boundary
        // friction exactly where lambda < 3.
        let p = SkirtParams::default();
        for k in 0..=21 {
            let h = 1e-6 + 1e-6 * k as f64;
            let c = contact(&p, 0.01, 7.0, h, -1e-3);
            let (w_a, a_a) = p.gt.load_and_area_closed_form(p.asperity_model, h, p.radius, 0.5 * p.length, p.width);
            assert_eq!(c.asperity_force, w_a);
            let want_b = if h / p.gt.sigma < 3.0 { tribology::friction::boundary_friction(&p.boundary, a_a, w_a) } else { 0.0 };
            assert_eq!(c.boundary_friction, want_b);
        }
    }
}
