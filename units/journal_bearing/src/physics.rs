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
//!
//! The force and its partials share one evaluation of the closed form's angles
//! ([`ShortBearingFilm`]), and [`BearingState`] holds everything the outputs and
//! the Jacobian of one input state come from, so that the unit can keep it from
//! its outputs for the Jacobian at the same inputs. Each angle is computed by
//! the same operations in the same order as when force and partials were
//! computed apart: the results are the same to the bit (tests:
//! `shared_film_trigonometry_gives_the_separate_results_to_the_bit`).

use std::f64::consts::PI;
pub use tribology::journal::{petroff_torque, JournalKinematics, EPS_FILM_MAX, OMEGA_REG, W_FLOOR};
/// Bearing data (the shared journal-bearing parameters). Defaults: E6 main bearing.
pub use tribology::journal::JournalParams as BearingParams;
/// Everything the bearing reports for one state (the shared journal-bearing outputs).
pub use tribology::journal::JournalOutputs as BearingOutputs;
/// Vogel viscosity of the oil from its temperature (the shared law with its clamp).
pub use tribology::journal::oil_viscosity as vogel_viscosity;

/// The closed form of the Guembel short-bearing film at one state: the
/// Sommerfeld angles of the ends of the positive region, their trigonometry,
/// and the three integrals `J_ss, J_sc, J_cc` of the module docs. Built once
/// ([`ShortBearingFilm::new`]), it gives the film force
/// ([`ShortBearingFilm::force`]) and its partials
/// ([`ShortBearingFilm::partials`]) without computing its angles again: the
/// force and the partials share every sine, cosine and arctangent, each
/// computed by the same operations in the same order as when they were
/// computed apart (so the results are the same to the bit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShortBearingFilm {
    /// `eta R L^3 / (2 c^2)` [N s].
    pub k: f64,
    pub eps: f64,
    pub a: f64,
    pub b: f64,
    /// `1 - eps^2` and its square root.
    q: f64,
    sq: f64,
    /// Per end of the positive region, `theta0` and `theta0 + pi`: the angle,
    /// its reduction `r` to [-pi, pi) (`theta - 2 pi k`) with `sin r`, `cos r`,
    /// the Sommerfeld angle `gamma` with `sin gamma`, `cos gamma`, `sin 2 gamma`.
    theta: [f64; 2],
    r: [f64; 2],
    sin_r: [f64; 2],
    cos_r: [f64; 2],
    gamma: [f64; 2],
    sin_g: [f64; 2],
    cos_g: [f64; 2],
    sin_2g: [f64; 2],
    pub j_ss: f64,
    pub j_sc: f64,
    pub j_cc: f64,
}

impl ShortBearingFilm {
    /// The film at eccentricity ratio `eps` in [0, 1) and kinematic factors
    /// `a`, `b` [1/s] (module docs), `k = eta R L^3 / (2 c^2)`; `None` for
    /// `(a, b) = (0, 0)` (no rotation and no motion: no film force).
    pub fn new(k: f64, eps: f64, a: f64, b: f64) -> Option<ShortBearingFilm> {
        if a == 0.0 && b == 0.0 {
            return None;
        }
        let theta0 = b.atan2(a);
        let theta = [theta0, theta0 + PI];
        let q = 1.0 - eps * eps;
        let sq = q.sqrt();
        // gamma(theta), continuous and increasing: gamma(theta + 2 pi k) = gamma(theta) + 2 pi k.
        let mut r = [0.0; 2];
        let (mut sin_r, mut cos_r, mut gamma) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        let (mut sin_g, mut cos_g, mut sin_2g) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        for i in 0..2 {
            let kk = ((theta[i] + PI) / (2.0 * PI)).floor();
            r[i] = theta[i] - 2.0 * PI * kk; // in [-pi, pi)
            (sin_r[i], cos_r[i]) = r[i].sin_cos();
            gamma[i] = 2.0 * PI * kk + (sq * sin_r[i]).atan2(cos_r[i] + eps);
            (sin_g[i], cos_g[i]) = gamma[i].sin_cos();
            sin_2g[i] = (2.0 * gamma[i]).sin();
        }
        let g_ss = |i: usize| 0.5 * gamma[i] - 0.25 * sin_2g[i];
        let g_sc = |i: usize| 0.5 * sin_g[i].powi(2) + eps * cos_g[i];
        let g_cc = |i: usize| (0.5 + eps * eps) * gamma[i] + 0.25 * sin_2g[i] - 2.0 * eps * sin_g[i];
        let j_ss = (g_ss(1) - g_ss(0)) / (q * sq);
        let j_sc = (g_sc(1) - g_sc(0)) / (q * q);
        let j_cc = (g_cc(1) - g_cc(0)) / (q * q * sq);
        Some(ShortBearingFilm { k, eps, a, b, q, sq, theta, r, sin_r, cos_r, gamma, sin_g, cos_g, sin_2g, j_ss, j_sc, j_cc })
    }

    /// The film force `(F_r, F_t)` [N] in the line-of-centres frame.
    pub fn force(&self) -> (f64, f64) {
        let ShortBearingFilm { k, a, b, j_ss, j_sc, j_cc, .. } = *self;
        (k * (a * j_sc - b * j_cc), k * (a * j_ss - b * j_sc))
    }

    /// The partials of [`Self::force`], `([dF_r/da, dF_r/db, dF_r/deps], [dF_t/da, dF_t/db, dF_t/deps])`
    /// (derivation: [`short_bearing_film_partials`]).
    pub fn partials(&self) -> ([f64; 3], [f64; 3]) {
        let ShortBearingFilm { k, eps, a, b, q, sq, j_ss, j_sc, j_cc, .. } = *self;
        // d gamma / d eps at fixed theta; sin theta, cos theta are those of its
        // reduction r when r is theta itself (bit for bit), else computed.
        let dgamma = |i: usize| -> f64 {
            let (s, c) = if self.r[i].to_bits() == self.theta[i].to_bits() { (self.sin_r[i], self.cos_r[i]) } else { (self.theta[i].sin(), self.theta[i].cos()) };
            -s / (sq * (1.0 + eps * c))
        };
        let (dg1, dg2) = (dgamma(0), dgamma(1));
        let (sin_g, cos_g, gamma) = (self.sin_g, self.cos_g, self.gamma);
        let d_ss = |i: usize| sin_g[i].powi(2);
        let d_sc = |i: usize| sin_g[i] * (cos_g[i] - eps);
        let d_cc = |i: usize| 0.5 + eps * eps + 0.5 * (2.0 * gamma[i]).cos() - 2.0 * eps * cos_g[i];
        let e_sc = |i: usize| cos_g[i];
        let e_cc = |i: usize| 2.0 * eps * gamma[i] - 2.0 * sin_g[i];
        let (q15, q2, q25) = (q * sq, q * q, q * q * sq);
        let dj_ss = (d_ss(1) * dg2 - d_ss(0) * dg1) / q15 + 3.0 * eps * j_ss / q;
        let dj_sc = (e_sc(1) - e_sc(0) + d_sc(1) * dg2 - d_sc(0) * dg1) / q2 + 4.0 * eps * j_sc / q;
        let dj_cc = (e_cc(1) - e_cc(0) + d_cc(1) * dg2 - d_cc(0) * dg1) / q25 + 5.0 * eps * j_cc / q;
        (
            [k * j_sc, -k * j_cc, k * (a * dj_sc - b * dj_cc)],
            [k * j_ss, -k * j_sc, k * (a * dj_ss - b * dj_sc)],
        )
    }
}

/// Film force components of the Guembel short bearing in the line-of-centres
/// frame, `(F_r, F_t)` [N], for eccentricity ratio `eps` in [0, 1) and the
/// kinematic factors `a`, `b` [1/s] of the module docs. `k = eta R L^3 / (2 c^2)`.
pub fn short_bearing_film_force(k: f64, eps: f64, a: f64, b: f64) -> (f64, f64) {
    ShortBearingFilm::new(k, eps, a, b).map_or((0.0, 0.0), |f| f.force())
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
    ShortBearingFilm::new(k, eps, a, b).map_or(([0.0; 3], [0.0; 3]), |f| f.partials())
}

pub use tribology::journal::ASPERITY_FD_STEP;

/// Everything the outputs and the force Jacobian of one input state are
/// computed from: the kinematics and the film's closed form (`None` without
/// rotation and motion). A pure function of the parameters and the inputs
/// ([`BearingState::new`]); the unit keeps the last one so that the Jacobian
/// at the inputs it was computed for does not compute it again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BearingState {
    pub kinematics: JournalKinematics,
    pub film: Option<ShortBearingFilm>,
    /// The journal speed [rad/s].
    pub omega: f64,
}

impl BearingState {
    /// The state at journal position `(x, y)` [m], velocity `(vx, vy)` [m/s]
    /// and speed `omega` [rad/s], viscosity `params.viscosity`.
    ///
    /// Never inlined: with constant parameters the compiler would fold `powi`
    /// with the host's `pow`, which may round differently in the last bit from
    /// the run-time multiplications; a call must give the same bits wherever it
    /// is made (the unit is compared with [`evaluate`] bit for bit).
    #[inline(never)]
    pub fn new(params: &BearingParams, x: f64, y: f64, vx: f64, vy: f64, omega: f64) -> BearingState {
        let (r, l, c, eta) = (params.radius, params.length, params.clearance, params.viscosity);
        let kinematics = JournalKinematics::new(c, x, y, vx, vy, omega);
        let film = ShortBearingFilm::new(eta * r * l.powi(3) / (2.0 * c * c), kinematics.eps_f, kinematics.a, kinematics.b);
        BearingState { kinematics, film, omega }
    }

    /// The bearing outputs of this state (as [`evaluate`]). Never inlined, as [`Self::new`].
    #[inline(never)]
    pub fn outputs(&self, params: &BearingParams) -> BearingOutputs {
        let film = self.film.map_or((0.0, 0.0), |f| f.force());
        tribology::journal::assemble(params, &self.kinematics, self.omega, film, petroff_torque(params, self.omega, self.kinematics.eps_f))
    }

    /// The force Jacobian of this state (as [`force_jacobian`]). Never inlined, as [`Self::new`].
    #[inline(never)]
    pub fn force_jacobian(&self, params: &BearingParams) -> Option<[[f64; 5]; 2]> {
        let e = self.kinematics.e;
        if e.is_nan() || e <= 0.0 {
            return None;
        }
        let film = self.film?;
        let (dfr, dft) = film.partials();
        Some(self.kinematics.force_jacobian(params, self.omega, film.force(), dfr, dft))
    }
}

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
    BearingState::new(params, x, y, vx, vy, omega).force_jacobian(params)
}

/// The bearing outputs for journal position `(x, y)` [m], velocity `(vx, vy)`
/// [m/s] and journal speed `omega` [rad/s] (bushing fixed), with the viscosity
/// `params.viscosity` (the caller substitutes [`vogel_viscosity`] when wanted).
///
/// Never inlined, as [`BearingState::new`].
#[inline(never)]
pub fn evaluate(params: &BearingParams, x: f64, y: f64, vx: f64, vy: f64, omega: f64) -> BearingOutputs {
    BearingState::new(params, x, y, vx, vy, omega).outputs(params)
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
