//! The journal-bearing interface shared by the short and the finite-width
//! bearing units: their parameters ([`JournalParams`], E6 defaults), the
//! journal kinematics ([`JournalKinematics`]), the output assembly
//! ([`assemble`] into [`JournalOutputs`]) and their constants; the film
//! model is what differs.
//!
//! Architecture invariant: plain numerics on the bearing input vector
//! `[x, y, vx, vy, omega, oil_temperature]`; no FMI types.

use crate::{composite_modulus, GreenwoodTripp, StatFunctions};
use e6_data::admissibility::{self, Inadmissible};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Largest eccentricity ratio the film is evaluated at.
pub const EPS_FILM_MAX: f64 = 0.999;
/// Loads below this are taken as this in the friction coefficient and the
/// Sommerfeld number, which are undefined for an unloaded bearing [N].
pub const W_FLOOR: f64 = 1e-3;
/// Speed scale of the regularised sign of the boundary friction [rad/s].
pub const OMEGA_REG: f64 = 0.1;

/// Bearing data. Defaults: E6 main bearing (docs/model.md section 2, thesis Table 5.6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JournalParams {
    /// Journal radius R [m].
    pub radius: f64,
    /// Bearing length L [m].
    pub length: f64,
    /// Radial clearance c [m].
    pub clearance: f64,
    /// Dynamic viscosity eta [Pa s] (used when `use_vogel` is false).
    pub viscosity: f64,
    /// Take the viscosity from the oil temperature by Vogel's law instead ([`oil_viscosity`]).
    pub use_vogel: bool,
    /// Asperity contact data.
    pub roughness: GreenwoodTripp,
    /// Pressure coefficient of boundary shear strength varsigma [-].
    pub boundary_shear_coefficient: f64,
}

impl Default for JournalParams {
    fn default() -> Self {
        JournalParams {
            radius: e6_data::bearing::RADIUS,
            length: e6_data::bearing::LENGTH,
            clearance: e6_data::bearing::CLEARANCE,
            viscosity: e6_data::bearing::VISCOSITY,
            use_vogel: false,
            roughness: GreenwoodTripp {
                // Assumed: composite roughness of a ground journal on a bearing lining.
                sigma: e6_data::bearing::SIGMA,
                // Thesis Table 5.9 (skirt) values, reused for want of bearing data.
                zeta_beta_sigma: e6_data::roughness::ZETA_BETA_SIGMA,
                sigma_over_beta: e6_data::roughness::SIGMA_OVER_BETA,
                // Steel journal (200 GPa, 0.3) on an aluminium-alloy lining (70 GPa, 0.33).
                e_star: composite_modulus(e6_data::bearing::E_JOURNAL, e6_data::bearing::NU_JOURNAL, e6_data::bearing::E_LINING, e6_data::bearing::NU_LINING),
                functions: StatFunctions::Exact,
            },
            boundary_shear_coefficient: e6_data::friction::VARSIGMA,
        }
    }
}

impl JournalParams {
    /// Check the parameters are physical; the error names the first one at fault.
    pub fn validate(&self) -> Result<(), Inadmissible> {
        admissibility::positive(&[
            ("radius", self.radius),
            ("length", self.length),
            ("clearance", self.clearance),
            ("viscosity", self.viscosity),
            ("sigma", self.roughness.sigma),
            ("e_star", self.roughness.e_star),
        ])?;
        admissibility::non_negative(&[
            ("zeta_beta_sigma", self.roughness.zeta_beta_sigma),
            ("sigma_over_beta", self.roughness.sigma_over_beta),
            ("boundary_shear_coefficient", self.boundary_shear_coefficient),
        ])?;
        if self.clearance >= self.radius {
            return Err(Inadmissible::new("clearance", self.clearance, "must be smaller than the radius"));
        }
        Ok(())
    }

    /// The parameters with the viscosity of the oil at `t_kelvin` when `use_vogel`.
    pub fn at_oil_temperature(&self, t_kelvin: f64) -> JournalParams {
        let mut p = self.clone();
        if p.use_vogel {
            p.viscosity = oil_viscosity(t_kelvin);
        }
        p
    }

    /// Asperity contact force `(F_r, F_t)` on the journal in the line-of-centres
    /// frame [N], from the actual eccentricity ratio `eps` (may exceed 1).
    /// `F_t = 0` by symmetry of the film about the line of centres.
    pub fn asperity_force(&self, eps: f64) -> (f64, f64) {
        (self.roughness.journal_radial_force(self.radius, self.length, self.clearance, eps), 0.0)
    }
}

/// The journal centre `(x, y)` relative to the bushing, its velocity and the
/// journal speed, in the line-of-centres frame (docs/model.md section 5):
/// `e = |(x, y)|`, `eps = e / c`, `psi = atan2(y, x)`, the film eccentricity
/// `eps_f = min(eps, EPS_FILM_MAX)` and the kinematic factors
/// `a = eps_f (omega - 2 psi_dot)`, `b = 2 eps_dot` [1/s], written without
/// division by `e` (the concentric journal is regular).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JournalKinematics {
    pub e: f64,
    pub eps: f64,
    pub psi: f64,
    /// `sin psi`, `cos psi`.
    pub sp: f64,
    pub cp: f64,
    pub eps_f: f64,
    pub a: f64,
    pub b: f64,
}

impl JournalKinematics {
    pub fn new(clearance: f64, x: f64, y: f64, vx: f64, vy: f64, omega: f64) -> Self {
        let c = clearance;
        let e = x.hypot(y);
        let eps = e / c;
        let psi = y.atan2(x);
        let (sp, cp) = psi.sin_cos();
        let eps_f = eps.min(EPS_FILM_MAX);
        let a = (omega * eps_f * c + 2.0 * (vx * sp - vy * cp)) / c;
        let b = 2.0 * (vx * cp + vy * sp) / c;
        JournalKinematics { e, eps, psi, sp, cp, eps_f, a, b }
    }
    /// `d eps / dt` [1/s].
    pub fn eps_dot(&self) -> f64 {
        0.5 * self.b
    }

    /// Jacobian of the force on the journal `(fx, fy)` with respect to
    /// `(x, y, vx, vy, omega)` (rows fx, fy) from the film force `(F_r, F_t)` and
    /// its partials `dfr`, `dft` in `(a, b, eps_f)`, the state's kinematics and
    /// journal speed `omega`: the film part chained with the polar frame,
    /// `d eps = (cos psi dx + sin psi dy) / c` (zero at and beyond `EPS_FILM_MAX`,
    /// where the film is frozen), `d psi = (-sin psi dx + cos psi dy) / e`,
    /// `da = omega d eps_f + b d psi + (2/c)(sin psi dvx - cos psi dvy) + eps_f d omega`,
    /// `db = -(a - omega eps_f) d psi + (2/c)(cos psi dvx + sin psi dvy)`, and the
    /// rotation to X/Y, `d fx = dF_r cos psi - dF_t sin psi - fy d psi`,
    /// `d fy = dF_r sin psi + dF_t cos psi + fx d psi`; the asperity part by a
    /// central difference in `eps` of [`JournalParams::asperity_force`] (step
    /// [`ASPERITY_FD_STEP`] `sigma / c`). The caller ensures `e > 0` (the polar
    /// frame is defined). Shared by the short and the finite-width bearing, which
    /// differ only in the film partials.
    pub fn force_jacobian(&self, params: &JournalParams, omega: f64, film_force: (f64, f64), dfr: [f64; 3], dft: [f64; 3]) -> [[f64; 5]; 2] {
        let JournalKinematics { e, eps, sp, cp, eps_f, a, b, .. } = *self;
        let c = params.clearance;
        let (fr_film, ft_film) = film_force;
        let fr_asp = params.asperity_force(eps).0;
        let d = ASPERITY_FD_STEP * params.roughness.sigma / c;
        let (e_hi, e_lo) = (eps + d, (eps - d).max(0.0));
        let fr_asp_hi = params.asperity_force(e_hi).0;
        let dfr_asp = if fr_asp != 0.0 || fr_asp_hi != 0.0 { (fr_asp_hi - params.asperity_force(e_lo).0) / (e_hi - e_lo) } else { 0.0 };
        let (fr, ft) = (fr_film + fr_asp, ft_film);
        let (fx, fy) = (fr * cp - ft * sp, fr * sp + ft * cp);
        let free = if eps < EPS_FILM_MAX { 1.0 } else { 0.0 };
        // Per input x, y, vx, vy, omega: d eps, d psi, and the direct parts of da, db.
        let deps = [cp / c, sp / c, 0.0, 0.0, 0.0];
        let dpsi = [-sp / e, cp / e, 0.0, 0.0, 0.0];
        let da_direct = [0.0, 0.0, 2.0 * sp / c, -2.0 * cp / c, eps_f];
        let db_direct = [0.0, 0.0, 2.0 * cp / c, 2.0 * sp / c, 0.0];
        let mut jac = [[0.0; 5]; 2];
        for i in 0..5 {
            let de_f = free * deps[i];
            let da = omega * de_f + b * dpsi[i] + da_direct[i];
            let db = -(a - omega * eps_f) * dpsi[i] + db_direct[i];
            let d_fr = dfr[0] * da + dfr[1] * db + dfr[2] * de_f + dfr_asp * deps[i];
            let d_ft = dft[0] * da + dft[1] * db + dft[2] * de_f;
            jac[0][i] = d_fr * cp - d_ft * sp - fy * dpsi[i];
            jac[1][i] = d_fr * sp + d_ft * cp + fx * dpsi[i];
        }
        jac
    }
}

/// Eccentricity step of the central difference of the asperity force in
/// [`JournalKinematics::force_jacobian`], in units of `sigma / c` (the scale on
/// which it varies): truncation about 1e-10 and round-off about 1e-11 relative.
pub const ASPERITY_FD_STEP: f64 = 1e-5;

/// Everything a journal bearing reports for one state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JournalOutputs {
    /// Force on the journal, global X [N] (film + asperity).
    pub fx: f64,
    /// Force on the journal, global Y [N].
    pub fy: f64,
    /// Friction torque about +Z on the journal [N m]; opposes omega.
    pub torque: f64,
    /// e / c (actual, not clamped) [-].
    pub eccentricity_ratio: f64,
    /// c - e [m]; negative means interference.
    pub h_min: f64,
    /// Attitude angle [rad]: from the load line (direction of the load the
    /// journal carries, = -F) to the line of centres, positive in the sense of
    /// positive omega; `atan2(F_t, -F_r)`. 0 when there is no force.
    pub attitude_angle: f64,
    /// |torque| / (R max(W, W_FLOOR)) [-].
    pub friction_coefficient: f64,
    /// Power dissipated, -torque * omega >= 0 [W].
    pub power_loss: f64,
    /// eta N L D (R/c)^2 / max(W, W_FLOOR), N = |omega| / (2 pi) [-].
    pub sommerfeld: f64,
    /// Magnitude of the asperity contact force [N] (> 0: contact is active).
    pub asperity_load: f64,
    /// Magnitude of the film force alone [N].
    pub film_load: f64,
    /// Viscosity used [Pa s].
    pub viscosity: f64,
}

/// Couette friction torque of the full film on the journal about +Z, Petroff
/// with its multiplier (thesis eq. 4.15): `-2 pi eta omega R^3 L / (c sqrt(1 - eps_f^2))` [N m].
pub fn petroff_torque(p: &JournalParams, omega: f64, eps_f: f64) -> f64 {
    let (r, l, c, eta) = (p.radius, p.length, p.clearance, p.viscosity);
    -2.0 * PI * eta * omega * r.powi(3) * l / (c * (1.0 - eps_f * eps_f).sqrt())
}

/// The outputs from the film force `film = (F_r, F_t)` and the film torque
/// `film_torque` [N m] of a bearing model at `k`, speed `omega`, viscosity
/// `p.viscosity`: the asperity force ([`JournalParams::asperity_force`]) and
/// its boundary friction `varsigma W_a R` (sign of `omega` regularised over
/// [`OMEGA_REG`]) are added, forces rotated to X/Y.
pub fn assemble(p: &JournalParams, k: &JournalKinematics, omega: f64, film: (f64, f64), film_torque: f64) -> JournalOutputs {
    let (r, l, c, eta) = (p.radius, p.length, p.clearance, p.viscosity);
    let (fr_film, ft_film) = film;
    let (fr_asp, ft_asp) = p.asperity_force(k.eps);
    let (fr, ft) = (fr_film + fr_asp, ft_film + ft_asp);
    let fx = fr * k.cp - ft * k.sp;
    let fy = fr * k.sp + ft * k.cp;
    // Without contact (the usual case) the total force is the film's, to the bit
    // up to the sign of a zero, which hypot ignores: one hypot serves both, and
    // the asperity load is hypot(0, 0) = +0 exactly.
    let no_contact = fr_asp == 0.0 && ft_asp == 0.0;
    let w = fr.hypot(ft);
    let asperity_load = if no_contact { 0.0 } else { fr_asp.hypot(ft_asp) };
    let film_load = if no_contact { w } else { fr_film.hypot(ft_film) };
    let sign_reg = omega / omega.hypot(OMEGA_REG);
    let torque = film_torque - p.boundary_shear_coefficient * asperity_load * r * sign_reg;
    let attitude_angle = if w > 0.0 { ft.atan2(-fr) } else { 0.0 };
    let n_rev = omega.abs() / (2.0 * PI);
    let w_eff = w.max(W_FLOOR);
    JournalOutputs {
        fx,
        fy,
        torque,
        eccentricity_ratio: k.eps,
        h_min: c - k.e,
        attitude_angle,
        friction_coefficient: torque.abs() / (r * w_eff),
        power_loss: (-torque * omega).max(0.0),
        sommerfeld: eta * n_rev * l * 2.0 * r * (r / c).powi(2) / w_eff,
        asperity_load,
        film_load,
        viscosity: eta,
    }
}

/// Central-difference step along `du` for the bearing inputs
/// `u0 = [x, y, vx, vy, omega, T]`: each component moves by at most
/// `relative` of its natural scale (clearance `c` for positions, `c * omega`
/// for velocities, `|omega|` for the speed, `|T|` for the temperature).
/// Zero when `du` is zero.
pub fn central_difference_step(u0: &[f64; 6], c: f64, du: &[f64; 6], relative: f64) -> f64 {
    let omega_scale = u0[4].abs().max(1.0);
    let v_scale = c * omega_scale;
    let scales = [c, c, v_scale.max(u0[2].abs()), v_scale.max(u0[3].abs()), omega_scale, u0[5].abs().max(1.0)];
    let t = (0..6).filter(|&i| du[i] != 0.0).map(|i| relative * scales[i] / du[i].abs()).fold(f64::INFINITY, f64::min);
    if t.is_finite() {
        t
    } else {
        0.0
    }
}

/// Oil viscosity of a journal bearing from its oil temperature [Pa s]: the
/// SAE 15W-40 Vogel law ([`crate::Vogel::default`], thesis eqs. 4.67/5.7)
/// with the temperature clamped to [223.15 K, 573.15 K] (the law is singular
/// at 203 K) and NaN read as 373.15 K: a documented fallback, never a NaN.
pub fn oil_viscosity(t_kelvin: f64) -> f64 {
    let t = if t_kelvin.is_nan() { 373.15 } else { t_kelvin.clamp(223.15, 573.15) };
    crate::Vogel::default().viscosity(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oil_viscosity_is_vogel_inside_the_range_and_clamped_outside() {
        // ln(eta[cP]) = -1.845 + 700.81 / (T - 203) at 100 C: 9.72 mPa s (docs/model.md section 2).
        let expected = 1e-3 * (-1.845f64 + 700.81 / (373.15 - 203.0)).exp();
        assert!((oil_viscosity(373.15) - expected).abs() < 1e-15);
        assert_eq!(oil_viscosity(100.0), oil_viscosity(223.15));
        assert_eq!(oil_viscosity(f64::NAN), oil_viscosity(373.15));
    }

    #[test]
    fn film_and_asperity_loads_are_reported_apart_with_and_without_contact() {
        // Hand values: a film force (F_r, F_t) = (3, 4) N has magnitude 5 N exactly;
        // without contact (eps 0.5: the film is everywhere thicker than 8 sigma)
        // the asperity load is +0 and the total is the film's; in contact (eps
        // 1.02) the film load stays 5 N and the total is |(3 + F_asp, 4)|.
        let p = JournalParams::default();
        let c = p.clearance;
        let free = JournalKinematics::new(c, 0.0, -0.5 * c, 0.0, 0.0, 188.5);
        let o = assemble(&p, &free, 188.5, (3.0, 4.0), 0.0);
        assert_eq!((o.film_load, o.asperity_load.to_bits()), (5.0, 0));
        assert_eq!(o.attitude_angle, 4.0f64.atan2(-3.0));
        let touching = JournalKinematics::new(c, 0.0, -1.02 * c, 0.0, 0.0, 188.5);
        let o = assemble(&p, &touching, 188.5, (3.0, 4.0), 0.0);
        let fr_asp = p.asperity_force(1.02).0;
        assert!(fr_asp < -1.0, "contact at eps 1.02: {fr_asp}");
        assert_eq!((o.film_load, o.asperity_load), (5.0, fr_asp.abs()));
        let w = (3.0 + fr_asp).hypot(4.0);
        assert_eq!(o.friction_coefficient, o.torque.abs() / (p.radius * w));
    }

    #[test]
    fn each_component_moves_by_at_most_the_relative_scale() {
        // Positions scale with the clearance, velocities with c * omega.
        let u0 = [1e-6, 0.0, 0.0, 0.0, 200.0, 373.0];
        let c = 30e-6;
        let t = central_difference_step(&u0, c, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1e-6);
        assert!((t - 1e-6 * c).abs() < 1e-20);
        let t = central_difference_step(&u0, c, &[0.0, 0.0, 2.0, 0.0, 0.0, 0.0], 1e-4);
        assert!((t - 1e-4 * c * 200.0 / 2.0).abs() < 1e-18);
        assert_eq!(central_difference_step(&u0, c, &[0.0; 6], 1e-6), 0.0);
    }
}
