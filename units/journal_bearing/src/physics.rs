//! Physics of the short-width (Ocvirk) journal bearing under dynamic load.
//!
//! What it is for: the force, friction torque and film data of one main bearing
//! of the E6 crankshaft, from the journal-centre position and velocity relative
//! to the (fixed) bushing and the journal speed. Plain functions, SI units, no
//! FMI types. It must never panic and never return a non-finite value for
//! finite inputs and accepted parameters.
//!
//! # Model (docs/model.md section 5; thesis sec. 4.3.1; Hamrock, Schmid and
//! Jacobson, *Fundamentals of Fluid Film Lubrication*, 2nd ed. 2004, ch. 10 and 15)
//!
//! Journal centre `(x, y)` relative to the bushing centre, `e = |(x, y)|`,
//! `eps = e / c`, line of centres `psi = atan2(y, x)`; `theta` is measured from
//! the position of *maximum* film (global angle `alpha = psi + pi + theta`, in
//! the sense of positive `omega`), `h = c (1 + eps cos theta)`. The short-bearing
//! Reynolds equation `d/dz(h^3 dp/dz) = 6 eta omega dh/dtheta + 12 eta dh/dt`
//! integrates to
//!
//! ```text
//! p(theta, z) = 3 eta / (c^2 (1 + eps cos theta)^3) (L^2/4 - z^2) (A sin theta - B cos theta)
//! A = eps (omega - 2 psi_dot) = (omega e + 2 (vx sin psi - vy cos psi)) / c
//! B = 2 eps_dot               = 2 (vx cos psi + vy sin psi) / c
//! ```
//!
//! (`A`, `B` are written without division by `e`, so the concentric journal is
//! regular.) Guembel (half-Sommerfeld) cavitation: negative pressures are set to
//! zero. `A sin theta - B cos theta = M sin(theta - theta0)` with
//! `theta0 = atan2(B, A)`, so the positive region is exactly the shifted pi
//! interval `(theta0, theta0 + pi)`. The film force on the journal in the
//! line-of-centres frame (`e_r` from bushing centre to journal centre, `e_t`
//! ahead of it in the sense of positive rotation) is
//!
//! ```text
//! F_r = K (A J_sc - B J_cc),  F_t = K (A J_ss - B J_sc),  K = eta R L^3 / (2 c^2)
//! J_ab = integral over (theta0, theta0+pi) of a(theta) b(theta) / (1 + eps cos theta)^3
//! ```
//!
//! evaluated **in closed form** with the Sommerfeld substitution
//! `1 + eps cos theta = (1 - eps^2) / (1 - eps cos gamma)`, under which the
//! integrands become trigonometric polynomials in `gamma`:
//!
//! ```text
//! J_ss = [gamma/2 - sin(2 gamma)/4] / (1-eps^2)^(3/2)
//! J_sc = [sin^2(gamma)/2 + eps cos gamma] / (1-eps^2)^2
//! J_cc = [(1/2 + eps^2) gamma + sin(2 gamma)/4 - 2 eps sin gamma] / (1-eps^2)^(5/2)
//! ```
//!
//! Steady check (`B = 0`, region `(0, pi)`): `F_r = -eta U L^3 eps^2 / (c^2 (1-eps^2)^2)`,
//! `F_t = pi eta U L^3 eps / (4 c^2 (1-eps^2)^(3/2))`, `U = omega R`.
//!
//! Friction torque on the journal, thesis eq. 4.15 (Petroff with its multiplier,
//! Couette shear over the whole circumference, the Poiseuille term is zero in
//! the short-bearing approximation): `T = -2 pi eta omega R^3 L / (c sqrt(1-eps^2))`.
//! **Sign**: `torque` is the torque about +Z on the journal; it opposes `omega`.
//!
//! # Near and beyond eps = 1
//!
//! The film formula is evaluated at `eps_f = min(eps, EPS_FILM_MAX)` with
//! `EPS_FILM_MAX = 0.999` (the film force saturates there, about 1e9 N for the
//! E6 bearing, and stays finite). Asperity contact (Greenwood-Tripp, see
//! [`tribology::GreenwoodTripp::journal_radial_force`]) is added with the actual film `h = c (1 + eps cos theta)`
//! (negative = interference), integrated over the exact arc where
//! `h < 8 sigma` (64-point Gauss-Legendre); it becomes significant below about
//! three sigma. Boundary friction of the asperities, `varsigma W_a R`, opposes
//! the rotation (`varsigma` = 0.17, docs/model.md section 2), with the sign of
//! `omega` regularised over 0.1 rad/s.

//!
//! # Film stiffness and damping
//!
//! [`force_jacobian`] gives the exact partials of `(fx, fy)` with respect to
//! `(x, y, vx, vy, omega)`: the closed form differentiated
//! ([`short_bearing_film_partials`]; the moving boundary `theta0` of the positive
//! region contributes nothing because the integrand vanishes at both its ends),
//! chained with the polar frame; the asperity part by a central difference in
//! `eps`. For the E6 bearing at 1800 rpm, journal at rest at eps 0.6 (load
//! 9.2 kN): stiffness `-dF/dq` = [[0.353, 0.995], [-0.370, 1.502]] e9 N/m
//! (Frobenius norm 1.87e9), damping `-dF/dv` = [[3.93, 3.75], [3.75, 10.55]] e6 N s/m
//! (symmetric, norm 1.25e7); at eps 0.8: norms 1.48e10 N/m and 6.37e7 N s/m.

use std::f64::consts::PI;
pub use tribology::journal::{petroff_torque, JournalKinematics, EPS_FILM_MAX, OMEGA_REG, W_FLOOR};
/// Bearing data (the shared journal-bearing parameters). Defaults: E6 main bearing.
pub use tribology::journal::JournalParams as BearingParams;
/// Everything the bearing reports for one state (the shared journal-bearing outputs).
pub use tribology::journal::JournalOutputs as BearingOutputs;
/// Vogel viscosity of the oil from its temperature (the shared law with its clamp).
pub use tribology::journal::oil_viscosity as vogel_viscosity;

/// Film force components of the Guembel short bearing in the line-of-centres
/// frame, `(F_r, F_t)` [N], for eccentricity ratio `eps` in [0, 1) and the
/// kinematic factors `a`, `b` [1/s] of the module docs. `k = eta R L^3 / (2 c^2)`.
pub fn short_bearing_film_force(k: f64, eps: f64, a: f64, b: f64) -> (f64, f64) {
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let theta0 = b.atan2(a);
    let (t1, t2) = (theta0, theta0 + PI);
    let q = 1.0 - eps * eps;
    let sq = q.sqrt();
    // gamma(theta), continuous and increasing: gamma(theta + 2 pi k) = gamma(theta) + 2 pi k.
    let gamma = |theta: f64| -> f64 {
        let k = ((theta + PI) / (2.0 * PI)).floor();
        let r = theta - 2.0 * PI * k; // in [-pi, pi)
        2.0 * PI * k + (sq * r.sin()).atan2(r.cos() + eps)
    };
    let (g1, g2) = (gamma(t1), gamma(t2));
    let g_ss = |g: f64| 0.5 * g - 0.25 * (2.0 * g).sin();
    let g_sc = |g: f64| 0.5 * g.sin().powi(2) + eps * g.cos();
    let g_cc = |g: f64| (0.5 + eps * eps) * g + 0.25 * (2.0 * g).sin() - 2.0 * eps * g.sin();
    let j_ss = (g_ss(g2) - g_ss(g1)) / (q * sq);
    let j_sc = (g_sc(g2) - g_sc(g1)) / (q * q);
    let j_cc = (g_cc(g2) - g_cc(g1)) / (q * q * sq);
    (k * (a * j_sc - b * j_cc), k * (a * j_ss - b * j_sc))
}

/// Partial derivatives of the Guembel short-bearing film force of
/// [`short_bearing_film_force`]: `([dF_r/da, dF_r/db, dF_r/deps], [dF_t/da, dF_t/db, dF_t/deps])`,
/// exact (differentiated closed form), for `(a, b) != (0, 0)` and `eps` in [0, 1).
///
/// Derivation. `F = K integral_{theta0}^{theta0+pi} (a sin - b cos)(cos | sin) / (1 + eps cos)^3`,
/// with the region boundary `theta0 = atan2(b, a)` moving with `a`, `b` and (through `a`)
/// with the state. By Leibniz's rule `dF/dtheta0 = K [integrand(theta0 + pi) - integrand(theta0)]`,
/// and the integrand vanishes at both ends, since `a sin theta - b cos theta = M sin(theta - theta0)`
/// is zero there: **the boundary terms drop**, and the partials are those of the closed form
/// at a fixed region, `dF_r/da = K J_sc`, `dF_r/db = -K J_cc`, `dF_t/da = K J_ss`,
/// `dF_t/db = -K J_sc`, `dF_r/deps = K (a dJ_sc/deps - b dJ_cc/deps)` and so on. With
/// `J = [G(gamma_2) - G(gamma_1)] / (1 - eps^2)^m` (m = 3/2, 2, 5/2 for ss, sc, cc) and the
/// Sommerfeld angle at fixed `theta`, `d gamma/d eps = -sin theta / (sqrt(1 - eps^2) (1 + eps cos theta))`:
///
/// ```text
/// dJ/deps = [G_eps(g2) - G_eps(g1) + G'(g2) dg2/deps - G'(g1) dg1/deps] / q^m + 2 m eps J / q
/// G_ss' = sin^2 g,               G_ss_eps = 0
/// G_sc' = sin g cos g - eps sin g, G_sc_eps = cos g
/// G_cc' = 1/2 + eps^2 + cos(2g)/2 - 2 eps cos g, G_cc_eps = 2 eps g - 2 sin g
/// ```
///
/// At `(a, b) = (0, 0)` the force is only positively homogeneous in `(a, b)` (not
/// differentiable); zeros are returned there and callers must not use them.
pub fn short_bearing_film_partials(k: f64, eps: f64, a: f64, b: f64) -> ([f64; 3], [f64; 3]) {
    if a == 0.0 && b == 0.0 {
        return ([0.0; 3], [0.0; 3]);
    }
    let theta0 = b.atan2(a);
    let (t1, t2) = (theta0, theta0 + PI);
    let q = 1.0 - eps * eps;
    let sq = q.sqrt();
    let gamma = |theta: f64| -> f64 {
        let k = ((theta + PI) / (2.0 * PI)).floor();
        let r = theta - 2.0 * PI * k;
        2.0 * PI * k + (sq * r.sin()).atan2(r.cos() + eps)
    };
    let dgamma = |theta: f64| -> f64 { -theta.sin() / (sq * (1.0 + eps * theta.cos())) };
    let (g1, g2) = (gamma(t1), gamma(t2));
    let (dg1, dg2) = (dgamma(t1), dgamma(t2));
    let g_ss = |g: f64| 0.5 * g - 0.25 * (2.0 * g).sin();
    let g_sc = |g: f64| 0.5 * g.sin().powi(2) + eps * g.cos();
    let g_cc = |g: f64| (0.5 + eps * eps) * g + 0.25 * (2.0 * g).sin() - 2.0 * eps * g.sin();
    let d_ss = |g: f64| g.sin().powi(2);
    let d_sc = |g: f64| g.sin() * (g.cos() - eps);
    let d_cc = |g: f64| 0.5 + eps * eps + 0.5 * (2.0 * g).cos() - 2.0 * eps * g.cos();
    let e_sc = |g: f64| g.cos();
    let e_cc = |g: f64| 2.0 * eps * g - 2.0 * g.sin();
    let (q15, q2, q25) = (q * sq, q * q, q * q * sq);
    let j_ss = (g_ss(g2) - g_ss(g1)) / q15;
    let j_sc = (g_sc(g2) - g_sc(g1)) / q2;
    let j_cc = (g_cc(g2) - g_cc(g1)) / q25;
    let dj_ss = (d_ss(g2) * dg2 - d_ss(g1) * dg1) / q15 + 3.0 * eps * j_ss / q;
    let dj_sc = (e_sc(g2) - e_sc(g1) + d_sc(g2) * dg2 - d_sc(g1) * dg1) / q2 + 4.0 * eps * j_sc / q;
    let dj_cc = (e_cc(g2) - e_cc(g1) + d_cc(g2) * dg2 - d_cc(g1) * dg1) / q25 + 5.0 * eps * j_cc / q;
    (
        [k * j_sc, -k * j_cc, k * (a * dj_sc - b * dj_cc)],
        [k * j_ss, -k * j_sc, k * (a * dj_ss - b * dj_sc)],
    )
}

pub use tribology::journal::ASPERITY_FD_STEP;

/// Exact Jacobian of the force on the journal `(fx, fy)` with respect to
/// `(x, y, vx, vy, omega)` (rows fx, fy), viscosity `params.viscosity`.
///
/// Film part: [`short_bearing_film_partials`], chained with the polar frame and
/// with the asperity part added by [`JournalKinematics::force_jacobian`].
///
/// `None` where the force is not differentiable or the polar frame is
/// undefined: at the bushing centre (`e = 0`) and for `(a, b) = (0, 0)` (no
/// rotation and no motion); callers then fall back to finite differences.
pub fn force_jacobian(params: &BearingParams, x: f64, y: f64, vx: f64, vy: f64, omega: f64) -> Option<[[f64; 5]; 2]> {
    let (r, l, c, eta) = (params.radius, params.length, params.clearance, params.viscosity);
    let kin = JournalKinematics::new(c, x, y, vx, vy, omega);
    let JournalKinematics { e, eps_f, a, b, .. } = kin;
    if e.is_nan() || e <= 0.0 {
        return None;
    }
    if a == 0.0 && b == 0.0 {
        return None;
    }
    let k = eta * r * l.powi(3) / (2.0 * c * c);
    let (fr_film, ft_film) = short_bearing_film_force(k, eps_f, a, b);
    let (dfr, dft) = short_bearing_film_partials(k, eps_f, a, b);
    Some(kin.force_jacobian(params, omega, (fr_film, ft_film), dfr, dft))
}

/// The bearing outputs for journal position `(x, y)` [m], velocity `(vx, vy)`
/// [m/s] and journal speed `omega` [rad/s] (bushing fixed), with the viscosity
/// `params.viscosity` (the caller substitutes [`vogel_viscosity`] when wanted).
///
/// Never inlined: with constant parameters the compiler would fold `powi`
/// with the host's `pow`, which may round differently in the last bit from
/// the run-time multiplications; a call must give the same bits wherever it
/// is made (the unit is compared with this function bit for bit).
#[inline(never)]
pub fn evaluate(params: &BearingParams, x: f64, y: f64, vx: f64, vy: f64, omega: f64) -> BearingOutputs {
    let (r, l, c, eta) = (params.radius, params.length, params.clearance, params.viscosity);
    let k = JournalKinematics::new(c, x, y, vx, vy, omega);
    let film = short_bearing_film_force(eta * r * l.powi(3) / (2.0 * c * c), k.eps_f, k.a, k.b);
    tribology::journal::assemble(params, &k, omega, film, petroff_torque(params, omega, k.eps_f))
}

/// Steady closed forms of the short bearing (docs/model.md section 5, thesis
/// eqs. 4.11-4.13): `(W_r, W_t)` [N] for `U = omega R`.
pub fn steady_closed_form(params: &BearingParams, eps: f64, omega: f64) -> (f64, f64) {
    let (r, l, c, eta) = (params.radius, params.length, params.clearance, params.viscosity);
    let u = omega * r;
    let q = 1.0 - eps * eps;
    let wr = eta * u * l.powi(3) * eps * eps / (c * c * q * q);
    let wt = PI * eta * u * l.powi(3) * eps / (4.0 * c * c * q.powf(1.5));
    (wr, wt)
}
