//! Physics of the piston skirt: the thesis four-point model (thesis sec.
//! 5.5.5-5.5.6; docs/model.md section 6).
//!
//! Four contact points: top (`t`) and bottom (`b`) skirt edge, each on the thrust
//! (`t`, +X) and anti-thrust (`a`, -X) side. With `e_top`, `e_bot` the lateral
//! displacements of the edges (positive towards +X) and `c` the radial clearance:
//!
//! `h_tt = c - e_top`, `h_ta = c + e_top`, `h_bt = c - e_bot`, `h_ba = c + e_bot`,
//!
//! and the squeeze velocities follow (`dh_tt/dt = -de_top`, ...). Each point is a
//! rigid parabolic line contact `h(x) = h_m + x^2/(2R)` of width `b`
//! (circumferential, 58 mm) and axial length `L` (20 mm) around the minimum film,
//! sliding at the piston speed `u`, solved by [`tribology::reynolds`] (fully
//! flooded inlet, Reynolds exit). Normal force = `b W'(h, hdot)` + Greenwood-Tripp
//! asperity load. Viscosity from the liner temperature at the piston position `s`
//! (Vogel).
//!
//! **Films at or below zero**: the hydrodynamic solution uses the smooth film
//! `h_eff >= h_floor` of [`tribology::reynolds::effective_film`] (`h_floor` =
//! 0.1 um by default, `h_eff = h` above 2.1 um), so the hydrodynamic force stays
//! bounded, while the
//! asperity load uses the true `h` (negative = interference) and keeps growing
//! (`F_5/2(lambda)` grows like `|lambda|^2.5`): the force stays finite, continuous
//! and monotonic, and asperity contact carries the load.
//!
//! Friction per point (thesis Fig. 5.21): viscous shear over the face (Newtonian,
//! Eyring above tau0 point by point), plus boundary friction `tau0 A_a + varsigma W_a`
//! where `lambda = h/sigma < 3`. The boundary part is given the direction of `u`
//! through `u / sqrt(u^2 + u_reg^2)` (default `u_reg` = 1 mm/s) so it vanishes
//! smoothly at the dead centres instead of jumping.
//!
//! Sign conventions (docs/model.md sections 1 and 8): the four normal forces
//! are magnitudes of the force *on the piston*, each pushing it away from its
//! wall. A thrust-side force pushes the piston towards -X, an anti-thrust force
//! towards +X: the crank train applies `F_x,top = f_ta - f_tt` at the top edge and
//! `F_x,bot = f_ba - f_bt` at the bottom edge. `friction` is the axial force on
//! the piston along +Y, opposing `u`; `power_loss = -friction * u >= 0`.
//!
//! Derivatives: [`derivatives`] gives the analytic Jacobian of the four normal
//! forces (and of the total asperity load) with respect to the six inputs;
//! [`evaluate_with_states`] hands over the four line-contact states it solved so
//! that the Jacobian at the same inputs needs no further Reynolds solve.
//!
//! Asperity load and area over the parabolic face: the closed forms of
//! [`GreenwoodTripp::load_profile_closed_form`] (`(5 pi/16) F_3` and
//! `(16/15) F_5/2` of the minimum-film `lambda`, one table evaluation each; the
//! 64-point quadrature only where the face cuts the band, films below -76 um).
//!
//! Cost (callgrind, `examples/cost.rs` over the inline-4 trace): about 8400
//! instructions per evaluation of the four points, half of it the Reynolds
//! solve (rupture root from a table guess and one Newton step, `phi_trig`), a
//! fifth the viscous shear; the asperity part is a few hundred. The real
//! contact area is only computed where it is used (boundary friction, `lambda < 3`).
//!
//! Must never: panic, or return non-finite outputs for finite inputs.

use e6_data::admissibility::{self, Inadmissible};
use serde::{Deserialize, Serialize};
use tribology::friction::{boundary_friction, shear_force_per_width, BoundaryFriction, ShearModel};
use tribology::greenwood_tripp::{AsperityModel, GreenwoodTripp};
use tribology::lubricant::{LinerTemperature, Vogel};
use tribology::reynolds::{effective_film, effective_film_slope, LineContact, LineContactSolution};

pub mod derivatives;
pub use derivatives::{jacobian, HydroState, PointPartials, SkirtJacobian};

/// Skirt parameters (E6 defaults, docs/model.md section 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkirtParams {
    /// Radial skirt clearance c \[m\].
    pub clearance: f64,
    /// Contact width b (circumferential) \[m\].
    pub width: f64,
    /// Contact length L (axial) \[m\].
    pub length: f64,
    /// Profile radius R \[m\].
    pub radius: f64,
    /// Greenwood-Tripp data (sigma, zeta beta sigma, sigma/beta, E*).
    pub gt: GreenwoodTripp,
    pub asperity_model: AsperityModel,
    pub liner: LinerTemperature,
    pub vogel: Vogel,
    pub boundary: BoundaryFriction,
    pub shear: ShearModel,
    /// Boundary friction is added below this film parameter (thesis: 3).
    pub lambda_boundary: f64,
    /// Film scale of the softplus floor of the hydrodynamic film \[m\].
    pub h_floor: f64,
    /// Regularisation speed of the boundary friction direction \[m/s\].
    pub u_reg: f64,
}

impl Default for SkirtParams {
    fn default() -> Self {
        SkirtParams {
            clearance: e6_data::skirt::CLEARANCE,
            width: e6_data::skirt::WIDTH,
            length: e6_data::skirt::LENGTH,
            radius: e6_data::skirt::RADIUS,
            gt: GreenwoodTripp::e6_skirt(),
            asperity_model: AsperityModel::Profile,
            liner: LinerTemperature { t_tdc: e6_data::liner::T_TDC, t_bdc: e6_data::liner::T_BDC, stroke: e6_data::engine::STROKE },
            vogel: Vogel::default(),
            boundary: BoundaryFriction::default(),
            shear: ShearModel::EyringSwitch,
            lambda_boundary: 3.0,
            h_floor: 1e-7,
            u_reg: 1e-3,
        }
    }
}

impl SkirtParams {
    /// Check the parameters; the error names the first bad one.
    pub fn validate(&self) -> Result<(), Inadmissible> {
        let pos = [
            ("clearance", self.clearance),
            ("width", self.width),
            ("length", self.length),
            ("radius", self.radius),
            ("h_floor", self.h_floor),
            ("u_reg", self.u_reg),
        ];
        admissibility::each(&pos, |v| v > 0.0 && v.is_finite(), "must be positive and finite")?;
        self.gt.validate("e_liner")?;
        self.liner.validate(&self.vogel)?;
        self.boundary.validate()?;
        if !(self.lambda_boundary >= 0.0) {
            return Err(Inadmissible::new("lambda_boundary", self.lambda_boundary, "must be >= 0"));
        }
        Ok(())
    }
}

/// Result at one contact point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactResult {
    /// Film h (can be <= 0: interference) \[m\].
    pub h: f64,
    /// Total normal force on the piston, away from the wall \[N\].
    pub normal_force: f64,
    pub hydro_force: f64,
    pub asperity_force: f64,
    /// Viscous and boundary friction magnitudes \[N\].
    pub viscous_friction: f64,
    pub boundary_friction: f64,
    /// Boundary friction times its regularised direction factor (0..1) \[N\].
    pub boundary_friction_directed: f64,
    pub p_max: f64,
    pub lambda: f64,
}

/// The hydrodynamic line-contact solution at one point: the effective film
/// `h_eff(h)` and its squeeze velocity `dh_dt h_eff'(h)` solved by
/// [`LineContact::solve`] (the part of [`contact`] the derivatives reuse).
pub fn hydro_solution(p: &SkirtParams, eta: f64, u: f64, h: f64, dh_dt: f64) -> LineContactSolution {
    let hf = p.h_floor;
    let h_eff = effective_film(h, hf);
    // The squeeze velocity of the effective film.
    let dh_eff = dh_dt * effective_film_slope(h, hf);
    LineContact { radius: p.radius }.solve(eta, u, h_eff, dh_eff)
}

/// Normal force and friction at one point of film `h`, squeeze `dh_dt`,
/// sliding speed `u`, viscosity `eta`.
pub fn contact(p: &SkirtParams, eta: f64, u: f64, h: f64, dh_dt: f64) -> ContactResult {
    contact_with_solution(p, eta, u, h, dh_dt).0
}

/// [`contact`] together with the hydrodynamic solution it used.
///
/// The real asperity contact area is only needed for the boundary friction,
/// so it is computed only where `lambda < lambda_boundary` (the same results
/// as computing it always, at half the asperity cost for `3 <= lambda < 12`).
pub fn contact_with_solution(p: &SkirtParams, eta: f64, u: f64, h: f64, dh_dt: f64) -> (ContactResult, LineContactSolution) {
    let sol = hydro_solution(p, eta, u, h, dh_dt);
    let hydro = p.width * sol.load_per_width;
    let half = 0.5 * p.length;
    let lambda = p.gt.lambda(h);
    let (w_a, bound) = if lambda < p.lambda_boundary {
        let (w_a, a_a) = p.gt.load_and_area_closed_form(p.asperity_model, h, p.radius, half, p.width);
        (w_a, boundary_friction(&p.boundary, a_a, w_a))
    } else {
        (p.gt.load_profile_or_uniform_closed_form(p.asperity_model, h, p.radius, half, p.width), 0.0)
    };
    let visc = p.width * shear_force_per_width(p.shear, &sol, half, p.boundary.tau0);
    let dir = u.abs() / (u * u + p.u_reg * p.u_reg).sqrt();
    let c = ContactResult {
        h,
        normal_force: hydro + w_a,
        hydro_force: hydro,
        asperity_force: w_a,
        viscous_friction: visc,
        boundary_friction: bound,
        boundary_friction_directed: bound * dir,
        p_max: sol.p_max,
        lambda,
    };
    (c, sol)
}

/// The unit's inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SkirtInputs {
    /// Lateral displacement of the top / bottom skirt edge, +X towards thrust \[m\].
    pub e_top: f64,
    pub e_bot: f64,
    /// Their velocities \[m/s\].
    pub de_top: f64,
    pub de_bot: f64,
    /// Piston axial velocity, + towards the head \[m/s\].
    pub u: f64,
    /// Piston distance below TDC \[m\].
    pub s: f64,
}

/// All outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SkirtOutputs {
    /// Contacts in the order tt, ta, bt, ba.
    pub contacts: [ContactResult; 4],
    /// Axial friction force on the piston along +Y \[N\] (opposes u).
    pub friction: f64,
    pub friction_viscous: f64,
    pub friction_boundary: f64,
    /// |friction| / sum of normal forces.
    pub friction_coefficient: f64,
    /// -friction * u \[W\].
    pub power_loss: f64,
    pub viscosity: f64,
    pub temperature: f64,
    /// Sum of the asperity loads \[N\].
    pub asperity_load: f64,
    /// Net lateral force on the piston, +X \[N\] (= f_ta + f_ba - f_tt - f_bt).
    pub lateral_force: f64,
    /// Highest film pressure over the four points \[Pa\].
    pub p_max: f64,
    /// Smallest of the four films \[m\].
    pub h_min: f64,
}

/// Films and squeeze velocities (tt, ta, bt, ba) from the edge motion.
pub fn films(c: f64, i: &SkirtInputs) -> ([f64; 4], [f64; 4]) {
    ([c - i.e_top, c + i.e_top, c - i.e_bot, c + i.e_bot], [-i.de_top, i.de_top, -i.de_bot, i.de_bot])
}

/// Evaluate the four-point model.
pub fn evaluate(p: &SkirtParams, i: &SkirtInputs) -> SkirtOutputs {
    evaluate_with_states(p, i).0
}

/// [`evaluate`] together with the four points' solved hydrodynamic states (tt,
/// ta, bt, ba), which [`derivatives::jacobian`] reuses at the same inputs.
pub fn evaluate_with_states(p: &SkirtParams, i: &SkirtInputs) -> (SkirtOutputs, [HydroState; 4]) {
    let temperature = p.liner.at(i.s);
    let eta = p.vogel.viscosity(temperature);
    let (h, hd) = films(p.clearance, i);
    let solved = [0, 1, 2, 3].map(|k| contact_with_solution(p, eta, i.u, h[k], hd[k]));
    let contacts = solved.map(|(c, _)| c);
    let states = solved.map(|(_, s)| HydroState::from(&s));
    let visc: f64 = contacts.iter().map(|c| c.viscous_friction).sum();
    let bound: f64 = contacts.iter().map(|c| c.boundary_friction_directed).sum();
    let sgn = if i.u > 0.0 {
        1.0
    } else if i.u < 0.0 {
        -1.0
    } else {
        0.0
    };
    let friction = -sgn * (visc + bound) + 0.0;
    let normal: f64 = contacts.iter().map(|c| c.normal_force).sum();
    let o = SkirtOutputs {
        contacts,
        friction,
        friction_viscous: -sgn * visc + 0.0, // + 0.0: no negative zero
        friction_boundary: -sgn * bound + 0.0,
        friction_coefficient: if normal > 0.0 { friction.abs() / normal } else { 0.0 },
        power_loss: -friction * i.u,
        viscosity: eta,
        temperature,
        asperity_load: contacts.iter().map(|c| c.asperity_force).sum(),
        lateral_force: contacts[1].normal_force + contacts[3].normal_force - contacts[0].normal_force - contacts[2].normal_force,
        p_max: contacts.iter().map(|c| c.p_max).fold(0.0, f64::max),
        h_min: h.iter().copied().fold(f64::INFINITY, f64::min),
    };
    (o, states)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(e_top: f64, e_bot: f64, u: f64) -> SkirtInputs {
        SkirtInputs { e_top, e_bot, de_top: 0.0, de_bot: 0.0, u, s: 0.05 }
    }

    #[test]
    fn centred_piston_has_balanced_forces_and_martin_loads() {
        // e = 0: all films equal c; each force is Martin's b * 2.4475 eta u R / c
        // (3 cos^2(atan 0.47513) = 2.44748) plus a negligible asperity load at lambda = 20.
        let p = SkirtParams::default();
        let o = evaluate(&p, &inputs(0.0, 0.0, 10.0));
        let eta = p.vogel.viscosity(p.liner.at(0.05));
        let want = p.width * 2.447_484 * eta * 10.0 * p.radius / p.clearance;
        for c in &o.contacts {
            assert!(((c.normal_force - want) / want).abs() < 1e-5, "{} vs {want}", c.normal_force);
        }
        assert!(o.lateral_force.abs() < 1e-9 * want);
    }

    #[test]
    fn displacement_towards_thrust_loads_the_thrust_side() {
        // Moving to +X thins the thrust films: their forces rise and push the piston back to -X.
        let p = SkirtParams::default();
        let o = evaluate(&p, &inputs(20e-6, 10e-6, 8.0));
        assert!(o.contacts[0].normal_force > o.contacts[1].normal_force);
        assert!(o.contacts[2].normal_force > o.contacts[3].normal_force);
        assert!(o.lateral_force < 0.0);
    }

    #[test]
    fn film_at_or_beyond_zero_is_carried_by_asperities_and_stays_finite() {
        let p = SkirtParams::default();
        let mut prev = 0.0;
        for k in 0..40 {
            let e = 30e-6 + 1e-6 * k as f64; // film from 10 um down to -29 um
            let o = evaluate(&p, &inputs(e, 0.0, 5.0));
            let c = o.contacts[0];
            assert!(c.normal_force.is_finite() && o.friction.is_finite() && o.power_loss.is_finite());
            assert!(c.normal_force > prev, "force must keep rising as the film closes (e = {e})");
            prev = c.normal_force;
            if c.h < -5e-6 {
                assert!(c.asperity_force > c.hydro_force, "asperities must carry the load at h = {}", c.h);
            }
        }
    }

    #[test]
    fn approach_adds_squeeze_load() {
        let p = SkirtParams::default();
        let mut i = inputs(10e-6, 0.0, 5.0);
        let base = evaluate(&p, &i).contacts[0].normal_force;
        i.de_top = 0.01; // moving towards thrust: the tt film closes
        let sq = evaluate(&p, &i);
        assert!(sq.contacts[0].normal_force > base && sq.contacts[1].normal_force < base);
    }

    #[test]
    fn friction_opposes_sliding_and_power_loss_is_positive() {
        let p = SkirtParams::default();
        for &u in &[12.0, -7.0] {
            let o = evaluate(&p, &inputs(25e-6, -10e-6, u));
            assert!(o.friction * u < 0.0 && o.power_loss > 0.0);
            assert!((o.power_loss + o.friction * u).abs() < 1e-12 * o.power_loss);
        }
        let o = evaluate(&p, &inputs(25e-6, 0.0, 0.0));
        assert_eq!(o.friction, 0.0);
        assert_eq!(o.power_loss, 0.0);
    }

    #[test]
    fn viscous_friction_of_a_centred_skirt_is_the_couette_integral() {
        // Newtonian shear eta u / h over the face up to the rupture point plus the
        // cavitated streamers; checked by Simpson in x (independent of the gamma form).
        let p = SkirtParams::default();
        let (eta, u, h) = (0.01, 10.0, 40e-6);
        let c = contact(&p, eta, u, h, 0.0);
        let sol = LineContact { radius: p.radius }.solve(eta, u, h, 0.0);
        let n = 100_000;
        let half = p.length / 2.0;
        let dx = 2.0 * half / n as f64;
        let g = |x: f64| {
            let hx = h + x * x / (2.0 * p.radius);
            let th = if x <= sol.x_rupture { 1.0 } else { (sol.h_rupture / hx).min(1.0) };
            th * eta * u / hx
        };
        let mut s = g(-half) + g(half);
        for k in 1..n {
            s += if k % 2 == 1 { 4.0 } else { 2.0 } * g(-half + dx * k as f64);
        }
        let want = p.width * s * dx / 3.0;
        assert!(((c.viscous_friction - want) / want).abs() < 1e-6);
        assert_eq!(c.boundary_friction, 0.0, "lambda = 20 > 3: no boundary friction");
    }

    #[test]
    fn boundary_friction_appears_below_lambda_3() {
        let p = SkirtParams::default();
        let c = contact(&p, 0.01, 5.0, 4e-6, 0.0); // lambda = 2
        let (w_a, a_a) = p.gt.load_and_area_closed_form(p.asperity_model, 4e-6, p.radius, p.length / 2.0, p.width);
        assert!(w_a > 0.0);
        assert!((c.boundary_friction - (2e6 * a_a + 0.17 * w_a)).abs() < 1e-12 * c.boundary_friction);
    }

    #[test]
    fn viscosity_follows_the_liner_temperature() {
        // At TDC the liner is hottest (125 C): thinnest oil.
        let p = SkirtParams::default();
        let top = evaluate(&p, &SkirtInputs { s: 0.0, ..inputs(0.0, 0.0, 1.0) });
        let bot = evaluate(&p, &SkirtInputs { s: p.liner.stroke, ..inputs(0.0, 0.0, 1.0) });
        assert!((top.viscosity - p.vogel.viscosity(398.15)).abs() < 1e-15);
        assert!(bot.viscosity > top.viscosity);
    }
}
