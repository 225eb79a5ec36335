//! Physics of the top compression ring with its thermal loop (thesis sec.
//! 5.5.7 and 4.5; docs/model.md section 7, which explains the model choices
//! and the thesis's options).
//!
//! - Flank (`back_pressure = flank`, default), quasi-static, +Y towards the head
//!   in the piston frame: `N = (p_below - p_gas) A_ax - m a - m g + F_f`,
//!   `A_ax = 2 pi r_ring w`; `N <= 0`: lower flank, `p_back = p_gas`; `N > 0`:
//!   upper flank, `p_back = p_below`. `piston_speed`: the thesis's rule.
//! - Radial balance `F_tension + (p_back - p_ref) B 2 pi r_ring = W_hydro + W_asp`
//!   (`p_ref = p_below`; `p_crankcase` with the thesis rule), solved for the
//!   nominal separation `h_nominal` of the mean planes: `film_model =
//!   average_flow` ([`tribology::average_flow`], Patir and Cheng, with
//!   Greenwood-Tripp; film `h_min = sigma F_1(-h_nominal/sigma) > 0`, no floor,
//!   steady film solution and asperity loads tabulated once per geometry,
//!   [`SteadyTable`]; Newton's method in `asinh(h / sigma)` on the tables'
//!   splines, Brent's where they do not apply, [`solve_film_average_flow`]) or
//!   `thesis` (smooth 1-D Reynolds film, [`tribology::reynolds`], floored at
//!   `h_floor`; Brent's method).
//! - Thermal loop (eqs 4.63, 4.66, 4.67) until `|h_new - h_old| <= tol |h_new|`:
//!   `T_in` from the liner at `z = s + ring_position`; `q = (rho u c_p h / 4 +
//!   k B / (2 h)) dT` with `q` the friction power (`heat_source =
//!   friction_power`) or `eta u^2 B / h` (`thesis_eq_4_63`); `T_c = T_in + k_r dT`,
//!   `k_r = 0.5`; `eta = Vogel(T_c)`. Secant steps after the second pass; not
//!   converging is reported (`converged = false`, a warning), never silent.
//!   `Pe = u h^2 / (2 alpha B)`, `alpha = k / (rho c_p)`; heat flows for the whole ring.
//! - Squeeze (`squeeze`, default off: the unit is then a pure function of its
//!   inputs): `(h - h_prev) / dt` over the macro step.
//! - Friction (thesis Fig. 5.21): viscous shear (Eyring above `tau0`) plus
//!   boundary friction `tau0 A_a + varsigma W_a` below `lambda_boundary`.
//!   `friction` is the axial force on the piston along +Y (opposes `u`);
//!   `power_loss = -friction * u`.
//! - Limits: at `u = 0` the asperities carry the net load (no heating, zero
//!   friction); a net load `<= W(h_lift)` lifts the ring off (`h_nominal =
//!   h_lift`, `lift_off = true`).
//!
//! Must never: panic, loop without bound, or return non-finite outputs for finite inputs.

use e6_data::admissibility::{self, Inadmissible};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use tribology::friction::{boundary_friction, shear_force_per_width, BoundaryFriction, ShearModel};
use tribology::greenwood_tripp::{composite_modulus, AsperityModel, GreenwoodTripp, StatFunctions};
use tribology::lubricant::{LinerTemperature, Vogel};
use tribology::reynolds::{effective_film, effective_film_slope, LineContact, LineContactSolution};
use tribology::average_flow::{mean_gap, AverageFlowContact, AverageFlowSolution, LogTable, Roughness, SteadyTable};
use tribology::roots::{brent, brent_from};

/// Oil properties for the energy balance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Oil {
    /// Density \[kg/m^3\].
    pub density: f64,
    /// Specific heat \[J/(kg K)\].
    pub specific_heat: f64,
    /// Thermal conductivity \[W/(m K)\].
    pub conductivity: f64,
    pub vogel: Vogel,
}

impl Oil {
    /// Thermal diffusivity `alpha = k / (rho c_p)` \[m^2/s\].
    pub fn diffusivity(&self) -> f64 {
        self.conductivity / (self.density * self.specific_heat)
    }
}

impl Default for Oil {
    /// SAE 15W-40 (docs/model.md section 2): 870 kg/m^3, 2000 J/(kg K), 0.128 W/(m K)
    /// (diffusivity 7.36e-8 m^2/s, thesis 7.38e-8 at 100 C), Vogel constants of eq. 4.67.
    fn default() -> Self {
        Oil { density: 870.0, specific_heat: 2000.0, conductivity: 0.128, vogel: Vogel::default() }
    }
}

/// Ring parameters (E6 defaults, docs/model.md section 2, thesis Table 5.10).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RingParams {
    /// Total radial ring tension \[N\].
    pub tension: f64,
    /// Face profile radius \[m\].
    pub face_radius: f64,
    /// Axial ring height (contact width B) \[m\].
    pub height: f64,
    /// Mean ring radius \[m\].
    pub ring_radius: f64,
    pub gt: GreenwoodTripp,
    pub asperity_model: AsperityModel,
    pub liner: LinerTemperature,
    /// Ring distance below the crown \[m\].
    pub ring_position: f64,
    pub p_crankcase: f64,
    pub oil: Oil,
    pub boundary: BoundaryFriction,
    pub shear: ShearModel,
    pub thermal_loop: bool,
    /// Relaxation factor k_r of eq. 4.66.
    pub relaxation: f64,
    /// Relative film convergence tolerance of the thermal loop.
    pub tolerance: f64,
    pub max_iterations: u32,
    pub squeeze: bool,
    pub lambda_boundary: f64,
    /// Floor of the hydrodynamic film \[m\].
    pub h_floor: f64,
    /// Film reported at lift-off \[m\].
    pub h_lift: f64,
    pub u_reg: f64,
    /// Film model: the rough-surface average flow model (default) or the thesis's smooth film.
    pub film_model: FilmModel,
    /// Heat source of the thermal loop.
    pub heat_source: HeatSource,
    /// How the pressure behind the ring is chosen.
    pub back_pressure: BackPressure,
    /// Gas pressure below the ring (second land) \[Pa\] (single-ring model: the crankcase pressure).
    pub p_below: f64,
    /// Ring mass \[kg\] (axial inertia force in the piston frame).
    pub ring_mass: f64,
    /// Radial wall width of the ring \[m\] (axial gas-force area `2 pi r_ring w`).
    pub radial_width: f64,
    /// Share of the roughness variance of the liner (the moving surface), in \[0, 1\].
    pub liner_roughness_share: f64,
}

/// Film model of the conjunction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum FilmModel {
    /// Mixed lubrication by the average flow model ([`tribology::average_flow`]):
    /// the oil flows through the mean gap, Greenwood-Tripp asperities carry the rest (default).
    #[default]
    AverageFlow,
    /// The thesis's quasi-static smooth film (1-D Reynolds of [`tribology::reynolds`] on the
    /// film floored at `h_floor`, infinite inlet) with Greenwood-Tripp asperities.
    Thesis,
}

/// Heat generated in the conjunction (the source of the thermal loop).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum HeatSource {
    /// The friction power dissipated there, (viscous + boundary friction) times `|u|` (default).
    #[default]
    FrictionPower,
    /// Thesis eq. 4.63: `eta u^2 B / h` over the full ring height at the minimum film
    /// (over-predicts: the E6 cycle at -30 deg gives 427 W against 81 W of friction power).
    ThesisEq463,
}

/// Pressure behind the ring.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum BackPressure {
    /// From the flank the ring sits on (axial force balance; default).
    #[default]
    Flank,
    /// The thesis (sec. 5.5.7): chamber pressure iff the piston moves up (`u >= 0`).
    PistonSpeed,
}

impl FilmModel {
    /// From the FMI string parameter `film_model`.
    pub fn parse(v: &str) -> Option<Self> {
        match v.trim() {
            "average_flow" => Some(FilmModel::AverageFlow),
            "thesis" => Some(FilmModel::Thesis),
            _ => None,
        }
    }
}

impl HeatSource {
    /// From the FMI string parameter `heat_source`.
    pub fn parse(v: &str) -> Option<Self> {
        match v.trim() {
            "friction_power" => Some(HeatSource::FrictionPower),
            "thesis_eq_4_63" => Some(HeatSource::ThesisEq463),
            _ => None,
        }
    }
}

impl BackPressure {
    /// From the FMI string parameter `back_pressure`.
    pub fn parse(v: &str) -> Option<Self> {
        match v.trim() {
            "flank" => Some(BackPressure::Flank),
            "piston_speed" => Some(BackPressure::PistonSpeed),
            _ => None,
        }
    }
}

impl Default for RingParams {
    /// The E6 ring (every number from `e6_data`).
    fn default() -> Self {
        use e6_data::{engine, friction, layout, liner, lubricant, ring, roughness, skirt};
        let gt = GreenwoodTripp {
            sigma: ring::SIGMA,
            zeta_beta_sigma: roughness::ZETA_BETA_SIGMA,
            sigma_over_beta: roughness::SIGMA_OVER_BETA,
            e_star: composite_modulus(skirt::E_LINER, skirt::NU_LINER, ring::E_RING, ring::NU_RING),
            functions: StatFunctions::Exact,
        };
        RingParams {
            tension: ring::TENSION,
            face_radius: ring::FACE_RADIUS,
            height: ring::HEIGHT,
            ring_radius: ring::RADIUS,
            gt,
            asperity_model: AsperityModel::Profile,
            liner: LinerTemperature { t_tdc: liner::T_TDC, t_bdc: liner::T_BDC, stroke: engine::STROKE },
            ring_position: layout::RING_BELOW_CROWN,
            p_crankcase: engine::P_CRANKCASE,
            oil: Oil {
                density: lubricant::DENSITY,
                specific_heat: lubricant::SPECIFIC_HEAT,
                conductivity: lubricant::CONDUCTIVITY,
                vogel: Vogel { a: lubricant::VOGEL_A, b: lubricant::VOGEL_B, c: lubricant::VOGEL_C },
            },
            boundary: BoundaryFriction { tau0: friction::TAU0, varsigma: friction::VARSIGMA },
            shear: ShearModel::EyringSwitch,
            thermal_loop: true,
            relaxation: 0.5,
            tolerance: 1e-6,
            max_iterations: 50,
            squeeze: false,
            lambda_boundary: 3.0,
            h_floor: 1e-9,
            h_lift: 50e-6,
            u_reg: 1e-3,
            film_model: FilmModel::AverageFlow,
            heat_source: HeatSource::FrictionPower,
            back_pressure: BackPressure::Flank,
            p_below: engine::P_CRANKCASE,
            ring_mass: ring::MASS,
            radial_width: ring::RADIAL_WIDTH,
            liner_roughness_share: ring::LINER_ROUGHNESS_SHARE,
        }
    }
}

impl RingParams {
    /// Circumference `2 pi r_ring` \[m\].
    pub fn circumference(&self) -> f64 {
        2.0 * PI * self.ring_radius
    }

    /// Check the parameters; the error names the first bad one.
    pub fn validate(&self) -> Result<(), Inadmissible> {
        let pos = [
            ("face_radius", self.face_radius),
            ("height", self.height),
            ("ring_radius", self.ring_radius),
            ("oil_density", self.oil.density),
            ("oil_specific_heat", self.oil.specific_heat),
            ("oil_conductivity", self.oil.conductivity),
            ("tolerance", self.tolerance),
            ("h_floor", self.h_floor),
            ("h_lift", self.h_lift),
            ("u_reg", self.u_reg),
        ];
        admissibility::each(&pos, |v| v > 0.0 && v.is_finite(), "must be positive and finite")?;
        if !(self.tension >= 0.0 && self.tension.is_finite()) {
            return Err(Inadmissible::new("tension", self.tension, "must be >= 0 and finite"));
        }
        self.gt.validate("e_liner")?;
        self.liner.validate(&self.oil.vogel)?;
        self.boundary.validate()?;
        if !(self.relaxation > 0.0 && self.relaxation <= 1.0) {
            return Err(Inadmissible::new("relaxation", self.relaxation, "must lie in (0, 1]"));
        }
        if self.max_iterations == 0 || self.max_iterations > 10_000 {
            return Err(Inadmissible::new("max_iterations", self.max_iterations as f64, "must lie in 1..=10000"));
        }
        if !(self.h_lift > 10.0 * self.h_floor) {
            return Err(Inadmissible::new("h_lift", self.h_lift, "must exceed 10 h_floor"));
        }
        if !(self.radial_width > 0.0 && self.radial_width.is_finite()) {
            return Err(Inadmissible::new("radial_width", self.radial_width, "must be positive and finite"));
        }
        if !(self.ring_mass >= 0.0 && self.ring_mass.is_finite()) {
            return Err(Inadmissible::new("ring_mass", self.ring_mass, "must be >= 0 and finite"));
        }
        if !(self.p_below >= 0.0 && self.p_below.is_finite()) {
            return Err(Inadmissible::new("p_below", self.p_below, "must be >= 0 and finite"));
        }
        if !((0.0..=1.0).contains(&self.liner_roughness_share)) {
            return Err(Inadmissible::new("liner_roughness_share", self.liner_roughness_share, "flow-factor data out of range: a variance share must lie in [0, 1]"));
        }
        if !(self.gt.sigma < 0.1 * self.height) {
            return Err(Inadmissible::new("sigma", self.gt.sigma, "must be far below the ring height (< 0.1 height)"));
        }
        if !(self.p_crankcase >= 0.0) {
            return Err(Inadmissible::new("p_crankcase", self.p_crankcase, "must be >= 0"));
        }
        if !(self.ring_position >= 0.0) {
            return Err(Inadmissible::new("ring_position", self.ring_position, "must be >= 0"));
        }
        Ok(())
    }
}

/// Inputs of one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RingInputs {
    /// Piston axial velocity, + towards the head \[m/s\].
    pub u: f64,
    /// Piston distance below TDC \[m\].
    pub s: f64,
    /// Chamber pressure (absolute) \[Pa\].
    pub p_gas: f64,
    /// Piston axial acceleration, + towards the head \[m/s^2\].
    pub a: f64,
}

/// Squeeze history: previous film and the step over which the new one is sought.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SqueezeHistory {
    pub h_prev: f64,
    pub dt: f64,
}

/// All outputs of one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RingOutputs {
    /// Axial friction force on the piston along +Y \[N\].
    pub friction: f64,
    pub friction_viscous: f64,
    pub friction_boundary: f64,
    /// Mean gap at the minimum section \[m\] (>= 0: `sigma F_1(-h_nominal/sigma)`).
    pub h_min: f64,
    /// Nominal separation of the mean planes at the minimum \[m\] (negative: asperity interference).
    pub h_nominal: f64,
    pub t_inlet: f64,
    pub t_contact: f64,
    /// Temperature rise dT of the energy balance (eq. 4.63's right-hand side) \[K\].
    pub delta_t: f64,
    pub viscosity: f64,
    pub w_hydro: f64,
    pub w_asperity: f64,
    /// Net radial load tension + gas force \[N\].
    pub f_net: f64,
    /// Thesis eq. 4.63 viscous heating `eta u^2 B / h` at the final state (for comparison) \[W\].
    pub q_viscous: f64,
    /// Heat generated, the source of the thermal loop (`heat_source`) \[W\].
    pub q_generated: f64,
    pub q_convection: f64,
    pub q_conduction: f64,
    pub peclet: f64,
    /// Peak hydrodynamic film pressure \[Pa\].
    pub p_max: f64,
    /// Peak asperity (Greenwood-Tripp nominal contact) pressure \[Pa\].
    pub p_asperity_max: f64,
    pub power_loss: f64,
    pub lambda: f64,
    pub iterations: u32,
    pub converged: bool,
    pub lift_off: bool,
    /// Squeeze velocity used \[m/s\].
    pub squeeze_velocity: f64,
    /// The ring sits on the lower groove flank (cylinder pressure behind it).
    pub on_lower_flank: bool,
    /// Pressure behind the ring \[Pa\].
    pub p_back: f64,
    /// Axial force on the ring along +Y without the liner friction \[N\]: gas, inertia, weight.
    pub f_axial: f64,
}

/// Hydrodynamic solution, hydrodynamic load and asperity load (and area) at film `h`.
fn loads(p: &RingParams, eta: f64, u: f64, h: f64, hdot: f64) -> (LineContactSolution, f64, f64, f64) {
    let h_eff = effective_film(h, p.h_floor);
    let sol = LineContact { radius: p.face_radius }.solve(eta, u, h_eff, hdot * effective_film_slope(h, p.h_floor));
    let lc = p.circumference();
    let (w_a, a_a) = p.gt.load_and_area(p.asperity_model, h, p.face_radius, 0.5 * p.height, lc);
    (sol, lc * sol.load_per_width, w_a, a_a)
}

/// Hydrodynamic plus asperity load \[N\] at film `h` (no area: the balance does not need it).
fn total_load(p: &RingParams, eta: f64, u: f64, h: f64, hdot: f64) -> f64 {
    let h_eff = effective_film(h, p.h_floor);
    let sol = LineContact { radius: p.face_radius }.solve(eta, u, h_eff, hdot * effective_film_slope(h, p.h_floor));
    let lc = p.circumference();
    p.circumference() * sol.load_per_width + p.gt.load_profile_or_uniform(p.asperity_model, h, p.face_radius, 0.5 * p.height, lc)
}

/// The film solving the radial balance for viscosity `eta`: `(h, lift_off)`.
///
/// For positive films the residual `ln W(h) - ln F_net` is solved in `ln h`
/// (nearly linear there: `W ~ 1/h` hydrodynamically), on
/// `[ln(1e-3 sigma), ln h_lift]`; only when even `h = 1e-3 sigma` cannot carry the
/// load (no sliding, heavy load) is the root sought in interference, linearly in
/// `h` on `[-20 sigma * 2^k, 1e-3 sigma]`. Both are Brent solves on checked brackets.
pub fn solve_film(p: &RingParams, eta: f64, u: f64, f_net: f64, squeeze: Option<SqueezeHistory>) -> (f64, bool) {
    let hdot = |h: f64| squeeze.map_or(0.0, |s| (h - s.h_prev) / s.dt);
    let load = |h: f64| total_load(p, eta, u, h, hdot(h));
    let hi = p.h_lift;
    let w_hi = load(hi);
    if !(f_net > w_hi) {
        return (hi, true);
    }
    let h_small = 1e-3 * p.gt.sigma;
    let w_small = load(h_small);
    if w_small >= f_net {
        let ln_f = f_net.ln();
        // + 1e-300: the asperity-only load of a very thick film underflows to zero.
        let r = brent(|y| (load(y.exp()) + 1e-300).ln() - ln_f, h_small.ln(), hi.ln(), 1e-11);
        return match r {
            Ok(r) => (r.x.exp(), false),
            Err(_) => (hi, true), // cannot happen: signs checked above
        };
    }
    // Interference: deep enough the asperity load exceeds any finite net load
    // (F_5/2 grows like |lambda|^2.5), so extending the bracket ends quickly.
    let mut lo = -20.0 * p.gt.sigma;
    let mut k = 0;
    while load(lo) < f_net && k < 60 {
        lo *= 2.0;
        k += 1;
    }
    if load(lo) < f_net {
        return (lo, false); // documented fallback: beyond anything the model can carry
    }
    match brent(|h| load(h) - f_net, lo, h_small, 1e-12 * p.gt.sigma) {
        Ok(r) => (r.x, false),
        Err(_) => (h_small, false),
    }
}

/// Temperature rise of eq. 4.63: `eta u^2 B / h = (rho u c_p h / 4 + k B / (2 h)) dT`.
pub fn temperature_rise(oil: &Oil, eta: f64, u: f64, h: f64, b: f64) -> f64 {
    let u = u.abs();
    if u == 0.0 || !(h > 0.0) {
        return 0.0;
    }
    let gen = eta * u * u * b / h;
    let cool = oil.density * u * oil.specific_heat * h / 4.0 + oil.conductivity * b / (2.0 * h);
    gen / cool
}

/// Temperature rise for a heat source `q` per unit circumference \[W/m\]:
/// `q = (rho u c_p h / 4 + k B / (2 h)) dT` (the cooling side of eq. 4.63).
pub fn temperature_rise_for_heat(oil: &Oil, q: f64, u: f64, h: f64, b: f64) -> f64 {
    let u = u.abs();
    if !(q > 0.0) || !(h > 0.0) {
        return 0.0;
    }
    let cool = oil.density * u * oil.specific_heat * h / 4.0 + oil.conductivity * b / (2.0 * h);
    let dt = q / cool;
    if dt.is_finite() { dt } else { 0.0 }
}

/// Net radial load of the thesis back pressure: chamber pressure iff `u >= 0`.
pub fn net_load(p: &RingParams, i: &RingInputs) -> f64 {
    let p_back = if i.u >= 0.0 { i.p_gas } else { p.p_crankcase };
    p.tension + (p_back - p.p_crankcase) * p.height * p.circumference()
}

/// Axial area of the ring on which the flank pressures act, `2 pi r_ring w` \[m^2\].
pub fn axial_area(p: &RingParams) -> f64 {
    p.circumference() * p.radial_width
}

/// Axial force on the ring along +Y without the liner friction \[N\]:
/// `(p_below - p_gas) A_ax - m a - m g` (gas below minus above, the inertia
/// force `-m a` in the piston frame, the weight).
pub fn axial_force_without_friction(p: &RingParams, i: &RingInputs) -> f64 {
    (p.p_below - i.p_gas) * axial_area(p) - p.ring_mass * i.a - p.ring_mass * e6_data::engine::GRAVITY
}

/// The average-flow contact of the ring face (width = ring height, symmetric crown).
pub fn face_contact(p: &RingParams) -> AverageFlowContact {
    AverageFlowContact {
        radius: p.face_radius,
        x_lo: -0.5 * p.height,
        x_hi: 0.5 * p.height,
        roughness: Roughness { sigma: p.gt.sigma, moving_share: p.liner_roughness_share },
    }
}

/// Film state at one nominal separation: hydrodynamic solution, loads, asperity area.
#[derive(Clone, Copy, Debug)]
struct FilmState {
    thesis: Option<LineContactSolution>,
    af: Option<AverageFlowSolution>,
    w_hydro: f64,
    w_asp: f64,
    a_asp: f64,
}

/// Asperity load and real contact area of the whole ring at nominal separation
/// `h`: from the tables (one cell location for both), else by the profile
/// quadrature. The area only enters the boundary friction, which acts below
/// `lambda_boundary`: above it the area is not computed (0) when the tables do
/// not give it, which halves the quadrature of thick films (`h > 11 sigma`).
fn asperity_load_and_area(p: &RingParams, t: &RingTables, h: f64) -> (f64, f64) {
    match t.asperity.eval_with(&t.area, h / p.gt.sigma) {
        (Some(w), Some(a)) => (w, a),
        _ => {
            let lc = p.circumference();
            if p.gt.lambda(h) < p.lambda_boundary {
                p.gt.load_and_area(p.asperity_model, h, p.face_radius, 0.5 * p.height, lc)
            } else {
                (p.gt.load_profile_or_uniform(p.asperity_model, h, p.face_radius, 0.5 * p.height, lc), 0.0)
            }
        }
    }
}

fn film_state(p: &RingParams, tables: Option<&RingTables>, eta: f64, u: f64, h: f64, hdot: f64) -> FilmState {
    match (p.film_model, tables) {
        (FilmModel::AverageFlow, None) => film_state(p, Some(&ring_tables(p)), eta, u, h, hdot),
        (FilmModel::Thesis, _) => {
            let (sol, w_h, w_a, a_a) = loads(p, eta, u, h, hdot);
            FilmState { thesis: Some(sol), af: None, w_hydro: w_h, w_asp: w_a, a_asp: a_a }
        }
        (FilmModel::AverageFlow, Some(t)) => {
            let c = face_contact(p);
            // Steady: the tabulated solution (SteadyTable: its error bounds against the solve are tested).
            let tabulated = if hdot == 0.0 { t.steady.solution_and_load1(&c, eta, u, h) } else { None };
            let lc = p.circumference();
            let hr = h / p.gt.sigma;
            let (w_a, a_a) = asperity_load_and_area(p, t, h);
            // The steady load from the same table the force balance used (it balances
            // to the root tolerance; the direct solve agrees to 3e-6).
            let (sol, w1) = match tabulated {
                Some((sol, w1)) => (sol, Some(w1)),
                None => (c.solve(eta, u, h, hdot), if hdot == 0.0 { t.steady.load1(hr) } else { None }),
            };
            let w_h = match w1 {
                Some(w1) => lc * eta * u.abs() * w1,
                None => lc * sol.load_per_width,
            };
            FilmState { thesis: None, af: Some(sol), w_hydro: w_h, w_asp: w_a, a_asp: a_a }
        }
    }
}

/// Average-flow film solving the radial balance for viscosity `eta`: `(h_nominal, lift_off)`.
///
/// The total load falls strictly with `h`, so the root is unique. It is found
/// in `y = asinh(h / sigma)` (linear near contact, logarithmic for thick
/// films): by Newton's method on `ln W(y) - ln F_net`
/// wherever the tables give the load and its slope (the steady film: no
/// squeeze, inside the tables), started at the film a thick hydrodynamic film
/// would have; else by Brent's method: the
/// hydrodynamic load is >= 0, so the root lies above the asperity-only root
/// `h_a` (`W_a(h_a) = F_net`, Brent on a checked bracket that is widened into
/// interference until it holds), and the residual `(W - F)/(W + F)` (finite
/// also where the mean gap no longer conducts and `W = inf`) is solved on
/// `[h_a, h_lift]`. Nothing here has a floor: `u = 0` gives `h_a` exactly.
pub fn solve_film_average_flow(p: &RingParams, eta: f64, u: f64, f_net: f64, squeeze: Option<SqueezeHistory>) -> (f64, bool) {
    let (h, lift, _) = solve_film_average_flow_near(p, &ring_tables(p), eta, u, f_net, squeeze, None);
    (h, lift)
}

/// A solved balance the next one starts from (the previous pass of the thermal
/// loop, with the same net load): its film, the viscosity it was solved for,
/// and its `y = asinh(h / sigma)` where the solver had it.
#[derive(Clone, Copy, Debug)]
struct BalanceStart {
    h: f64,
    eta: f64,
    y: Option<f64>,
}

/// [`solve_film_average_flow`] from a start `near` (returning the root's `y`
/// too, where the solver had it). Newton's method then starts at the start's
/// `y`. Where Brent's method is used, the root is bracketed around it
/// (half-width from the viscosity change: in the hydrodynamic limit `h ~ eta`,
/// so the root moves by at most `|ln(eta / eta_near)|` in `y`; the bracket
/// widens until it holds) and solved to the same tolerance: the same root,
/// fewer evaluations.
fn solve_film_average_flow_near(p: &RingParams, tables: &RingTables, eta: f64, u: f64, f_net: f64, squeeze: Option<SqueezeHistory>, near: Option<BalanceStart>) -> (f64, bool, Option<f64>) {
    let c = face_contact(p);
    let lc = p.circumference();
    let sigma = p.gt.sigma;
    let hdot = |h: f64| squeeze.map_or(0.0, |s| (h - s.h_prev) / s.dt);
    let asp_direct = |h: f64| p.gt.load_profile_or_uniform(p.asperity_model, h, p.face_radius, 0.5 * p.height, lc);
    let asp = |h: f64| tables.asperity.eval(h / sigma).unwrap_or_else(|| asp_direct(h));
    let eta_u = eta * u.abs();
    // The loads at `h = sigma sinh(y)` from the tables' own coordinate `y`.
    let hydro_y = |y: f64| {
        if squeeze.is_none() {
            if let Some(w1) = tables.steady.load1_asinh(y) {
                return lc * eta_u * w1;
            }
        }
        let h = sigma * y.sinh();
        lc * c.solve(eta, u, h, hdot(h)).load_per_width
    };
    let asp_y = |y: f64| tables.asperity.eval_asinh(y).unwrap_or_else(|| asp_direct(sigma * y.sinh()));
    // The asperity load falls with h; above 11 sigma it is below W_a(11 sigma)
    // (~1e-27 N), and once that is below half an ulp of the hydrodynamic load,
    // adding it cannot change the sum: skipped there (exact, no quadrature).
    let (w_a11, y_11) = (tables.w_a11, tables.y_11);
    let total_of = |y: f64, w_h: f64, w_a: &dyn Fn() -> f64| if y >= y_11 && w_h * 5e-17 > w_a11 { w_h } else { w_h + w_a() };
    let total_y = |y: f64| total_of(y, hydro_y(y), &|| asp_y(y));
    let hi = p.h_lift;
    let y_hi = tables.y_lift;
    // The load at the lift-off film: the steady film's from the tables' constants there.
    let w_hi = match (squeeze, tables.w1_lift) {
        (None, Some(w1)) => total_of(y_hi, lc * eta_u * w1, &|| tables.w_a_lift),
        _ => total_y(y_hi),
    };
    if !(f_net > w_hi) {
        return (hi, true, None);
    }
    let resid_of = |w: f64| if w.is_finite() { (w - f_net) / (w + f_net) } else { 1.0 };
    let resid = |y: f64| resid_of(total_y(y));
    let no_film = u == 0.0 && squeeze.is_none();
    let near = near.filter(|s| !no_film && s.h.is_finite() && s.h < hi && s.eta > 0.0);
    // Newton's method where the tables give the load and its slope (steady film).
    if !no_film && squeeze.is_none() {
        let start = match near {
            Some(s) => s.y.unwrap_or_else(|| (s.h / sigma).asinh()),
            None => hydrodynamic_start(p, w_hi, f_net),
        };
        if let Some(y) = newton_balance(tables, lc * eta_u, f_net, start) {
            return (sigma * y.sinh(), false, Some(y));
        }
    }
    if let Some(BalanceStart { h: h0, eta: eta0, .. }) = near {
        let y0 = (h0 / sigma).asinh();
        let r0 = resid(y0);
        if r0 == 0.0 {
            return (h0, false, None);
        }
        // r falls with y: the root lies above y0 iff r0 > 0.
        let up = r0 > 0.0;
        let mut d = 1.1 * (eta / eta0).ln().abs() + 1e-9;
        for _ in 0..40 {
            let y1 = if up { (y0 + d).min(y_hi) } else { y0 - d };
            let r1 = resid(y1);
            if (r1 > 0.0) != up || r1 == 0.0 {
                // The ends' residuals are known: Brent from them (the same iterates).
                let ((a, ra), (b, rb)) = if up { ((y0, r0), (y1, r1)) } else { ((y1, r1), (y0, r0)) };
                if let Ok(r) = brent_from(resid, a, ra, b, rb, 1e-11) {
                    return (sigma * r.x.sinh(), false, Some(r.x));
                }
                break;
            }
            if up && y1 >= y_hi {
                break; // cannot happen: f_net > total(h_lift) was checked
            }
            d *= 4.0;
        }
    }
    // Asperity-only root (the bracket starts inside the asperity table, -6 sigma
    // carries about 150 times the load at contact, and widens into interference).
    let mut lo = -6.0 * sigma;
    let mut w_lo = asp(lo);
    let mut k = 0;
    while w_lo < f_net && k < 60 {
        lo *= 2.0;
        w_lo = asp(lo);
        k += 1;
    }
    if w_lo < f_net {
        return (lo, false, None); // beyond anything the model can carry (documented fallback)
    }
    // F_5/2 is cut to zero above lambda = 12; W_a(11 sigma) ~ 1e-27 N (table range).
    // Solved in y = asinh(h / sigma) (the table's coordinate) to 1e-14 in y,
    // i.e. to 1e-14 sigma cosh(y) in h (below 1e-12 sigma down to -60 sigma).
    let y_top = if w_a11 < f_net { tables.y_top_11 } else { tables.y_top_12 };
    let h_a = match brent(|y| asp_y(y) - f_net, (lo / sigma).asinh(), y_top, 1e-14) {
        Ok(r) => sigma * r.x.sinh(),
        Err(_) => lo,
    };
    if no_film {
        return (h_a, false, None);
    }
    let y_lo = (h_a / sigma).asinh();
    match brent_from(resid, y_lo, resid(y_lo), y_hi, resid_of(w_hi), 1e-11) {
        Ok(r) => (sigma * r.x.sinh(), false, Some(r.x)),
        Err(_) => (h_a, false, None), // resid(y_lo) >= 0 > resid(y_hi): cannot happen
    }
}

/// Newton steps of [`newton_balance`] at most before it gives way to Brent's method.
const NEWTON_STEPS: u32 = 16;

/// The step below which [`newton_balance`] stops, in `y = asinh(h / sigma)`:
/// the step after it would be of order its square (quadratic convergence).
const NEWTON_STEP_TOL: f64 = 1e-9;

/// `ln` of the ratio below which the asperity load cannot change the total
/// (`W_a < 5e-17 W_h`, less than half an ulp): `-ln(5e-17)`.
const LN_NEGLIGIBLE: f64 = 37.534_508_668_465;

/// The start of a cold film balance in `y = asinh(h / sigma)`: the separation at
/// which a purely hydrodynamic thick film (`W ~ 1/h`) would carry `f_net`, given
/// the load `w_hi` at the lift-off film; the lift-off film itself where that is
/// not defined.
fn hydrodynamic_start(p: &RingParams, w_hi: f64, f_net: f64) -> f64 {
    let h_ratio = p.h_lift / p.gt.sigma * w_hi / f_net;
    if h_ratio > 0.0 && h_ratio.is_finite() {
        h_ratio.min(p.h_lift / p.gt.sigma).asinh()
    } else {
        (p.h_lift / p.gt.sigma).asinh()
    }
}

/// The steady film balance `W(y) = f_net` by Newton's method in `y = asinh(h /
/// sigma)` on `phi(y) = ln W(y) - ln f_net`, from `y_start`, with the loads and
/// their slopes from the tables' splines (`W = scale W_1 + W_a`, `scale = 2 pi
/// r_ring eta |u|`, the asperity load dropped where it is below half an ulp of
/// the film's, as the Brent balance drops it). `ln W` falls strictly with `y`
/// and is nearly linear in it (hydrodynamically `W ~ 1/h`), so Newton converges
/// in a few steps; it stops once a step is below [`NEWTON_STEP_TOL`] (the root
/// then to round-off, far inside Brent's 1e-11). `None` (the caller uses Brent's
/// method) where a table does not apply, the slope is not negative, or it has
/// not converged in [`NEWTON_STEPS`].
fn newton_balance(tables: &RingTables, scale: f64, f_net: f64, y_start: f64) -> Option<f64> {
    let (ln_f, ln_scale, ln_wa11, y_11) = (f_net.ln(), scale.ln(), tables.ln_w_a11, tables.y_11);
    let ln_total = |y: f64| -> Option<(f64, f64)> {
        let (v_h, s_h) = tables.steady.ln_load1_and_slope_asinh(y)?;
        let ln_wh = ln_scale + v_h;
        if y >= y_11 && ln_wh > ln_wa11 + LN_NEGLIGIBLE {
            return Some((ln_wh, s_h));
        }
        let (ln_wa, s_a) = tables.asperity.ln_and_slope_asinh(y)?;
        // ln(W_h + W_a) from the larger term: ln W = big + ln(1 + e), e = small / big.
        let ((big, s_big), (small, s_small)) = if ln_wh >= ln_wa { ((ln_wh, s_h), (ln_wa, s_a)) } else { ((ln_wa, s_a), (ln_wh, s_h)) };
        let e = (small - big).exp();
        Some((big + e.ln_1p(), (s_big + e * s_small) / (1.0 + e)))
    };
    let mut y = y_start;
    for _ in 0..NEWTON_STEPS {
        let (ln_w, slope) = ln_total(y)?;
        let phi = ln_w - ln_f;
        if phi == 0.0 {
            return Some(y);
        }
        if !(slope < 0.0) {
            return None;
        }
        let step = -phi / slope;
        y += step;
        if step.abs() <= NEWTON_STEP_TOL {
            return Some(y);
        }
    }
    None
}

/// Tables of one ring geometry (made once per distinct parameter set, filled as used).
struct RingTables {
    /// Steady solution of the face against `H_n` (load per unit width and unit `eta |u|`, exit, peak pressure).
    steady: SteadyTable,
    /// Asperity load of the whole ring \[N\] against `H_n` (below the profile cut).
    asperity: LogTable,
    /// Real contact area of the whole ring \[m^2\] against `H_n`.
    area: LogTable,
    /// Constants of the force balance for this geometry (computed once, as the
    /// balance computed them each time): the asperity load at `11 sigma` from the
    /// tables, `asinh(11)`, and in `y = asinh(h / sigma)` the lift-off film and the
    /// top ends `min(11 sigma, h_lift)`, `min(12 sigma, h_lift)` of the asperity-only bracket.
    w_a11: f64,
    y_11: f64,
    y_lift: f64,
    /// `ln W_a(11 sigma)` (Newton's test for a negligible asperity load).
    ln_w_a11: f64,
    /// At the lift-off film: `W_1` from the steady table and the asperity load (what the balance computed there).
    w1_lift: Option<f64>,
    w_a_lift: f64,
    y_top_11: f64,
    y_top_12: f64,
}

/// The tables for `p` from a small process-wide cache keyed by the exact bits of
/// the parameters they depend on (the film tables are pure functions of those:
/// a cache, not state; any parameter set gives the same numbers as a fresh build).
fn ring_tables(p: &RingParams) -> std::sync::Arc<RingTables> {
    use std::sync::{Arc, Mutex, OnceLock};
    // The key is a fixed array (no allocation per lookup: this runs every evaluation).
    type Cache = Mutex<Vec<([u64; 11], Arc<RingTables>)>>;
    static CACHE: OnceLock<Cache> = OnceLock::new();
    let key: [u64; 11] = [
        p.face_radius,
        p.height,
        p.ring_radius,
        p.gt.sigma,
        p.gt.zeta_beta_sigma,
        p.gt.sigma_over_beta,
        p.gt.e_star,
        p.liner_roughness_share,
        p.h_lift,
        (p.asperity_model == AsperityModel::Uniform) as u8 as f64,
        (p.gt.functions == StatFunctions::Teodorescu) as u8 as f64,
    ]
    .map(f64::to_bits);
    let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
    if let Some((_, t)) = cache.lock().unwrap_or_else(|e| e.into_inner()).iter().find(|(k, _)| *k == key) {
        return t.clone();
    }
    let c = face_contact(p);
    let lc = p.circumference();
    let sigma = p.gt.sigma;
    let (gt, model, radius, half) = (p.gt, p.asperity_model, p.face_radius, 0.5 * p.height);
    // Load and area from one profile integration per node (`load_and_area` gives
    // the load of `load_profile_or_uniform` exactly). The tables fill their nodes
    // as the evaluations reach them (LogTable: the same bits as a full build).
    let [asperity, area] = LogTable::new_many(
        move |h| {
            let (w, a) = gt.load_and_area(model, h * sigma, radius, half, lc);
            [w, a]
        },
        -40.0,
        11.0,
        0.004,
    );
    let h11 = 11.0 * sigma;
    let w_a11 = asperity.eval(h11 / sigma).unwrap_or_else(|| p.gt.load_profile_or_uniform(p.asperity_model, h11, p.face_radius, 0.5 * p.height, lc));
    let hi = p.h_lift;
    let steady = SteadyTable::new(c, -8.0, 1.01 * p.h_lift / sigma + 1.0);
    let y_lift = (hi / sigma).asinh();
    let w1_lift = steady.load1_asinh(y_lift);
    let w_a_lift = asperity.eval_asinh(y_lift).unwrap_or_else(|| p.gt.load_profile_or_uniform(p.asperity_model, sigma * y_lift.sinh(), p.face_radius, 0.5 * p.height, lc));
    let t = Arc::new(RingTables {
        steady,
        asperity,
        area,
        w_a11,
        y_11: 11f64.asinh(),
        y_lift,
        ln_w_a11: w_a11.ln(),
        w1_lift,
        w_a_lift,
        y_top_11: ((11.0 * sigma).min(hi) / sigma).asinh(),
        y_top_12: ((12.0 * sigma).min(hi) / sigma).asinh(),
    });
    let mut g = cache.lock().unwrap_or_else(|e| e.into_inner());
    if g.len() >= 32 {
        g.remove(0);
    }
    g.push((key, t.clone()));
    t
}

/// Viscous and boundary friction magnitudes \[N\] of a film state.
fn friction_parts(p: &RingParams, tables: Option<&RingTables>, st: &FilmState, h: f64) -> (f64, f64) {
    let lc = p.circumference();
    let visc = match (st.thesis, st.af) {
        (Some(sol), _) => lc * shear_force_per_width(p.shear, &sol, 0.5 * p.height, p.boundary.tau0),
        (_, Some(sol)) => {
            let c = face_contact(p);
            let eyring = p.shear == ShearModel::EyringSwitch;
            // Steady: the tabulated Newtonian friction (defined exactly where the
            // steady solution of film_state came from the table; it declines where
            // the Eyring switch could act). Else the integral over the solution.
            let tab = match tables {
                Some(t) if sol.squeeze_velocity == 0.0 => t.steady.shear_force_per_width(&c, sol.viscosity, sol.speed, sol.h_nominal, eyring, p.boundary.tau0),
                _ => None,
            };
            lc * tab.unwrap_or_else(|| c.shear_force_per_width(&sol, eyring, p.boundary.tau0))
        }
        _ => 0.0,
    };
    let bound = if p.gt.lambda(h) < p.lambda_boundary { boundary_friction(&p.boundary, st.a_asp, st.w_asp) } else { 0.0 };
    (visc, bound)
}

/// Viscous and boundary friction magnitudes \[N\] at film `h`, viscosity `eta`
/// (what a thermal-loop pass needs): as [`friction_parts`] of [`film_state`], but
/// from the tables alone where they apply (the steady friction table, the
/// asperity tables only below `lambda_boundary`), without the rest of the film state.
fn friction_at(p: &RingParams, tables: Option<&RingTables>, eta: f64, u: f64, h: f64, hdot: f64) -> (f64, f64) {
    if let (FilmModel::AverageFlow, Some(t), true) = (p.film_model, tables, hdot == 0.0) {
        let c = face_contact(p);
        if let Some(v) = t.steady.shear_force_per_width(&c, eta, u, h, p.shear == ShearModel::EyringSwitch, p.boundary.tau0) {
            let lc = p.circumference();
            let bound = if p.gt.lambda(h) < p.lambda_boundary {
                let (w_a, a_a) = asperity_load_and_area(p, t, h);
                boundary_friction(&p.boundary, a_a, w_a)
            } else {
                0.0
            };
            return (lc * v, bound);
        }
    }
    let st = film_state(p, tables, eta, u, h, hdot);
    friction_parts(p, tables, &st, h)
}

/// Film thickness of the heat balance: the thesis's floored film, or the mean gap.
fn heat_film(p: &RingParams, h: f64) -> f64 {
    match p.film_model {
        FilmModel::Thesis => effective_film(h, p.h_floor),
        FilmModel::AverageFlow => p.gt.sigma * mean_gap(h / p.gt.sigma),
    }
}

/// Temperature rise of one loop pass at film `h`, viscosity `eta`.
fn loop_rise(p: &RingParams, tables: Option<&RingTables>, eta: f64, u: f64, h: f64, hdot: f64) -> f64 {
    let hh = heat_film(p, h);
    match p.heat_source {
        HeatSource::ThesisEq463 => temperature_rise(&p.oil, eta, u, hh, p.height),
        HeatSource::FrictionPower => {
            if u == 0.0 {
                return 0.0;
            }
            let (visc, bound) = friction_at(p, tables, eta, u, h, hdot);
            let dir = u.abs() / (u * u + p.u_reg * p.u_reg).sqrt();
            let q = (visc + bound * dir) * u.abs() / p.circumference();
            temperature_rise_for_heat(&p.oil, q, u, hh, p.height)
        }
    }
}

fn solve_film_model(p: &RingParams, tables: Option<&RingTables>, eta: f64, u: f64, f_net: f64, squeeze: Option<SqueezeHistory>, near: Option<BalanceStart>) -> (f64, bool, Option<f64>) {
    match (p.film_model, tables) {
        (FilmModel::AverageFlow, Some(t)) => solve_film_average_flow_near(p, t, eta, u, f_net, squeeze, near),
        _ => {
            let (h, lift) = solve_film(p, eta, u, f_net, squeeze);
            (h, lift, None)
        }
    }
}

/// Evaluate the ring (flank, force balance, thermal loop, friction).
///
/// With `back_pressure = Flank` the flank is chosen from the axial force
/// balance `N = f_axial + friction` (module docs): the flank the
/// friction-free force `f_axial` points to is evaluated first (`f_axial <= 0`:
/// lower flank); if its friction keeps `N` on the same side it is the answer,
/// else the other flank is evaluated and taken if it is consistent. When
/// neither (or, by construction never needed, both) is consistent, the
/// friction-free balance decides (documented rule: the ring is then in
/// transit between the flanks, which a quasi-static model cannot resolve).
pub fn evaluate(p: &RingParams, i: &RingInputs, squeeze: Option<SqueezeHistory>) -> RingOutputs {
    match p.back_pressure {
        BackPressure::PistonSpeed => {
            let lower = i.u >= 0.0;
            let p_back = if lower { i.p_gas } else { p.p_crankcase };
            let mut o = evaluate_with_load(p, i, squeeze, net_load(p, i));
            o.on_lower_flank = lower;
            o.p_back = p_back;
            o.f_axial = axial_force_without_friction(p, i);
            o
        }
        BackPressure::Flank => {
            let fa = axial_force_without_friction(p, i);
            let eval = |lower: bool| {
                let p_back = if lower { i.p_gas } else { p.p_below };
                let f_net = p.tension + (p_back - p.p_below) * p.height * p.circumference();
                let mut o = evaluate_with_load(p, i, squeeze, f_net);
                o.on_lower_flank = lower;
                o.p_back = p_back;
                o.f_axial = fa;
                o
            };
            let consistent = |o: &RingOutputs| if o.on_lower_flank { fa + o.friction <= 0.0 } else { fa + o.friction > 0.0 };
            let first = eval(fa <= 0.0);
            if consistent(&first) {
                return first;
            }
            let second = eval(fa > 0.0);
            if consistent(&second) {
                second
            } else {
                first
            }
        }
    }
}

/// Evaluate the ring for a given net radial load (thermal loop, friction, heat).
pub fn evaluate_with_load(p: &RingParams, i: &RingInputs, squeeze: Option<SqueezeHistory>, f_net: f64) -> RingOutputs {
    let squeeze = if p.squeeze { squeeze } else { None };
    let t_in = p.liner.at(i.s + p.ring_position);
    let b = p.height;
    let mut t_c = t_in;
    let mut eta = p.oil.vogel.viscosity(t_c);
    // The film tables, fetched once per evaluation (average flow only).
    let tables = match p.film_model {
        FilmModel::AverageFlow => Some(ring_tables(p)),
        FilmModel::Thesis => None,
    };
    let tables = tables.as_deref();
    let (mut h, mut lift, mut y) = solve_film_model(p, tables, eta, i.u, f_net, squeeze, None);
    let hdot_of = |h: f64| squeeze.map_or(0.0, |s| (h - s.h_prev) / s.dt);
    let mut iterations = 1;
    let mut converged = true;
    if p.thermal_loop {
        converged = false;
        // The loop solves the fixed point T = g(T) = T_in + k_r dT(eta(T), h(T)).
        // Plain passes T <- g(T) converge linearly; from the second pass on, the
        // secant through the last two (T, g(T) - T) (same fixed point, same stopping
        // test) needs about 3 force balances instead of 5. A secant step that would
        // leave the physical side (below T_in) or is undefined falls back to g(T).
        let mut prev: Option<(f64, f64)> = None;
        for _ in 0..p.max_iterations {
            let dt = match (p.film_model, p.heat_source) {
                // The thesis path exactly as before (bit-for-bit).
                (FilmModel::Thesis, HeatSource::ThesisEq463) => temperature_rise(&p.oil, eta, i.u, effective_film(h, p.h_floor), b),
                _ => loop_rise(p, tables, eta, i.u, h, hdot_of(h)),
            };
            let g = t_in + p.relaxation * dt;
            let r = g - t_c;
            let next = match prev {
                Some((t0, r0)) if r != r0 => {
                    let sec = t_c - r * (t_c - t0) / (r - r0);
                    if sec.is_finite() && sec >= t_in {
                        sec
                    } else {
                        g
                    }
                }
                _ => g,
            };
            prev = Some((t_c, r));
            t_c = next;
            let eta_prev = eta;
            eta = p.oil.vogel.viscosity(t_c);
            let near = if lift { None } else { Some(BalanceStart { h, eta: eta_prev, y }) };
            let (h_new, l, y_new) = solve_film_model(p, tables, eta, i.u, f_net, squeeze, near);
            y = y_new;
            iterations += 1;
            let dh = (h_new - h).abs();
            h = h_new;
            lift = l;
            if dh <= p.tolerance * h.abs().max(1e-3 * p.gt.sigma) {
                converged = true;
                break;
            }
        }
    }
    let hdot = hdot_of(h);
    let st = film_state(p, tables, eta, i.u, h, hdot);
    let h_heat = heat_film(p, h);
    let lc = p.circumference();
    let ua = i.u.abs();
    let lambda = p.gt.lambda(h);
    let (visc, bound) = friction_parts(p, tables, &st, h);
    let dir = ua / (i.u * i.u + p.u_reg * p.u_reg).sqrt();
    let sgn = if i.u > 0.0 {
        1.0
    } else if i.u < 0.0 {
        -1.0
    } else {
        0.0
    };
    let friction = -sgn * (visc + bound * dir) + 0.0;
    let power_loss = -friction * i.u;
    let q_viscous = if ua > 0.0 { eta * ua * ua * b / h_heat * lc } else { 0.0 };
    let (delta_t, q_generated) = match p.heat_source {
        HeatSource::ThesisEq463 => (temperature_rise(&p.oil, eta, i.u, h_heat, b), q_viscous),
        HeatSource::FrictionPower => (temperature_rise_for_heat(&p.oil, power_loss.max(0.0) / lc, i.u, h_heat, b), power_loss.max(0.0)),
    };
    let q_convection = p.oil.density * ua * p.oil.specific_heat * h_heat * delta_t / 4.0 * lc;
    let q_conduction = if delta_t > 0.0 { p.oil.conductivity * delta_t * b / (2.0 * h_heat) * lc } else { 0.0 };
    let peclet = ua * h_heat * h_heat / (2.0 * p.oil.diffusivity() * b);
    let p_max = match (st.thesis, st.af) {
        (Some(sol), _) => sol.p_max,
        (_, Some(sol)) => sol.p_max,
        _ => 0.0,
    };
    let gap = p.gt.sigma * mean_gap(lambda);
    RingOutputs {
        friction,
        friction_viscous: -sgn * visc + 0.0, // + 0.0: no negative zero
        friction_boundary: -sgn * bound * dir + 0.0,
        h_min: gap,
        h_nominal: h,
        t_inlet: t_in,
        t_contact: t_c,
        delta_t,
        viscosity: eta,
        w_hydro: st.w_hydro,
        w_asperity: st.w_asp,
        f_net,
        q_viscous,
        q_generated,
        q_convection,
        q_conduction,
        peclet,
        p_max,
        p_asperity_max: p.gt.pressure(h),
        power_loss,
        lambda,
        iterations,
        converged,
        lift_off: lift,
        squeeze_velocity: hdot,
        on_lower_flank: true,
        p_back: f64::NAN,
        f_axial: 0.0,
    }
}

/// A synthetic engine cycle of ring inputs for tests and benchmarks: exact
/// slider-crank kinematics of the E6 (r = 55.5625 mm, l = 241.3 mm) at 1800 rpm
/// and a plausible gas pressure (0.95 bar intake, polytropic compression n = 1.35
/// at compression ratio 8, Wiebe heat release from -18 deg over 40 deg lifting the
/// pressure to about 35 bar near 10-15 deg, 1.1 bar exhaust). `theta` \[rad\] with 0
/// at firing TDC; returns `(u, s, p_gas)`.
pub fn synthetic_cycle_point(theta: f64) -> (f64, f64, f64) {
    let (r, l, omega) = (0.0555625, 0.2413, 1800.0 * 2.0 * PI / 60.0);
    let (sn, cs) = theta.sin_cos();
    let q = (1.0 - (r / l * sn).powi(2)).sqrt();
    let s = r * (1.0 - cs) + l * (1.0 - q);
    let u = -r * omega * sn * (1.0 + r * cs / (l * q));
    // Cycle angle in [-pi*2, 2 pi): -360..-180 intake, -180..0 compression, 0..180 power, 180..360 exhaust.
    let deg = (theta.to_degrees() + 360.0).rem_euclid(720.0) - 360.0;
    let cr = 8.0;
    let (vd, vc) = (2.0 * r, 2.0 * r / (cr - 1.0)); // per unit piston area
    let v = vc + s;
    let p = if deg < -180.0 {
        0.95e5
    } else if deg < 180.0 {
        let motored = 0.95e5 * ((vc + vd) / v).powf(1.35);
        let x = ((deg + 18.0) / 40.0).max(0.0);
        let xb = 1.0 - (-5.0 * x.powi(3)).exp();
        motored * (1.0 + 1.8 * xb)
    } else {
        1.1e5
    };
    (u, s, p)
}

/// [`synthetic_cycle_point`] as ring inputs, with the piston acceleration
/// `a = omega du/dtheta` (central difference, step 1e-5 rad: relative error ~1e-10).
pub fn synthetic_cycle_inputs(theta: f64) -> RingInputs {
    let (u, s, p_gas) = synthetic_cycle_point(theta);
    let d = 1e-5;
    let omega = 1800.0 * 2.0 * PI / 60.0;
    let a = omega * (synthetic_cycle_point(theta + d).0 - synthetic_cycle_point(theta - d).0) / (2.0 * d);
    RingInputs { u, s, p_gas, a }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iso() -> RingParams {
        RingParams { thermal_loop: false, ..RingParams::default() }
    }

    /// The thesis options (smooth film, eq. 4.63 heat, back pressure from the speed sign):
    /// the model the tests before the average flow model pinned, on the same code path.
    fn thesis() -> RingParams {
        RingParams { film_model: FilmModel::Thesis, heat_source: HeatSource::ThesisEq463, back_pressure: BackPressure::PistonSpeed, ..RingParams::default() }
    }

    fn thesis_iso() -> RingParams {
        RingParams { thermal_loop: false, ..thesis() }
    }

    #[test]
    fn isothermal_film_is_the_martin_closed_form_for_the_load() {
        // Hydrodynamic regime (lambda >> 3, here with a smooth 0.05 um surface):
        // F_net = 2 pi r W' with Martin's W' = 2.44748 eta u R / h
        //  =>  h = 2 pi r 2.44748 eta u R / F_net.
        // (thesis film model: this pins the smooth infinite-inlet solution as before)
        let mut p = thesis_iso();
        p.gt.sigma = 0.05e-6;
        for &(u, pg) in &[(12.0, 1.01325e5), (8.0, 3e5), (-10.0, 20e5), (3.0, 1.5e5)] {
            let i = RingInputs { u, s: 0.05, p_gas: pg, a: 0.0 };
            let o = evaluate(&p, &i, None);
            let eta = p.oil.vogel.viscosity(p.liner.at(0.05 + p.ring_position));
            let f = net_load(&p, &i);
            let want = p.circumference() * 2.447_484 * eta * u.abs() * p.face_radius / f;
            assert!(o.lambda > 5.0, "test must be hydrodynamic: lambda {}", o.lambda);
            assert!(((o.h_nominal - want) / want).abs() < 2e-5, "u {u}: {} vs {want}", o.h_nominal);
            assert!(((o.w_hydro + o.w_asperity - f) / f).abs() < 1e-8);
            assert_eq!(o.iterations, 1);
            assert_eq!(o.viscosity, eta);
        }
    }

    #[test]
    fn heat_flows_balance_viscous_heating_and_peclet_is_its_definition() {
        // Thesis heat source (eq. 4.63): the cooling terms balance eta u^2 B / h * 2 pi r.
        let p = thesis();
        let i = RingInputs { u: 14.0, s: 0.04, p_gas: 8e5, a: 0.0 };
        let o = evaluate(&p, &i, None);
        assert!(o.converged);
        // Viscous heating from the reported values: eta u^2 B / h * 2 pi r.
        let q_visc = o.viscosity * 14.0 * 14.0 * p.height / o.h_nominal * p.circumference();
        assert!(((o.q_convection + o.q_conduction - q_visc) / q_visc).abs() < 1e-12);
        assert!(((o.q_viscous - q_visc) / q_visc).abs() < 1e-12 && o.q_generated == o.q_viscous);
        // Pe = u h^2 / (2 alpha B), alpha = k / (rho c_p), from the reported film.
        let alpha = 0.128 / (870.0 * 2000.0);
        let pe = 14.0 * o.h_nominal * o.h_nominal / (2.0 * alpha * p.height);
        assert!(((o.peclet - pe) / pe).abs() < 1e-12);
        assert!(((o.peclet - o.q_convection / o.q_conduction) / pe).abs() < 1e-12);
        // The loop converged: the contact temperature is the relaxed rise of the final state.
        assert!((o.t_contact - (o.t_inlet + 0.5 * o.delta_t)).abs() < 1e-3 * o.delta_t.max(1e-3));
        assert!(o.t_contact > o.t_inlet);
    }

    #[test]
    fn heat_generated_is_the_friction_power() {
        // Default heat source: q_generated = -friction * u = power_loss (conservation of
        // energy in the conjunction), and the cooling terms carry exactly that heat.
        for film_model in [FilmModel::AverageFlow, FilmModel::Thesis] {
            let p = RingParams { film_model, ..RingParams::default() };
            for k in [-355i32, -330, -30, -5, 5, 30, 90, 200] {
                let i = synthetic_cycle_inputs((k as f64).to_radians());
                let o = evaluate(&p, &i, None);
                assert!(o.power_loss > 0.0, "{k}");
                assert!(((o.q_generated - o.power_loss) / o.power_loss).abs() < 1e-9, "{k}: {} vs {}", o.q_generated, o.power_loss);
                let cool = o.q_convection + o.q_conduction;
                assert!(((cool - o.power_loss) / o.power_loss).abs() < 1e-9, "{k}: cooling {cool} vs {}", o.power_loss);
                // The thesis source over-predicts it (full height at the minimum film).
                assert!(o.q_viscous > o.q_generated * 0.5 || k.abs() < 10, "{k}");
            }
        }
    }

    #[test]
    fn thermal_loop_thins_the_film() {
        // Heating lowers the viscosity, and the film follows.
        let i = RingInputs { u: 14.0, s: 0.04, p_gas: 8e5, a: 0.0 };
        let hot = evaluate(&RingParams::default(), &i, None);
        let cold = evaluate(&iso(), &i, None);
        assert!(hot.h_min < cold.h_min && hot.viscosity < cold.viscosity);
    }

    #[test]
    fn thicker_ring_runs_hotter() {
        // Thesis Fig. 7.30: a 4 mm ring runs hotter than the 3 mm ring. That follows from
        // the thesis's heat source (eq. 4.63: generation proportional to the height B),
        // so it is checked with that source. With the friction-power source (default)
        // the height enters through the cooling (conduction ~ B) and the film only: at
        // this point the 4 mm ring runs 0.18 K cooler (387.10 vs 387.29 K), not asserted.
        let i = RingInputs { u: 12.0, s: 0.03, p_gas: 10e5, a: 0.0 };
        for base in [thesis(), RingParams { heat_source: HeatSource::ThesisEq463, ..RingParams::default() }] {
            let r3 = evaluate(&base, &i, None);
            let r4 = evaluate(&RingParams { height: 4e-3, ..base.clone() }, &i, None);
            assert!(r3.converged && r4.converged);
            assert!(r4.t_contact > r3.t_contact, "{} vs {}", r4.t_contact, r3.t_contact);
        }
    }

    #[test]
    fn converges_over_a_whole_cycle() {
        let p = RingParams::default();
        let n = 720;
        let mut total = 0;
        for k in 0..n {
            let theta = -2.0 * PI + 4.0 * PI * k as f64 / n as f64;
            let o = evaluate(&p, &synthetic_cycle_inputs(theta), None);
            assert!(o.converged, "no convergence at {} deg", theta.to_degrees());
            assert!(o.iterations <= p.max_iterations + 1);
            for v in [o.friction, o.h_min, o.h_nominal, o.t_contact, o.viscosity, o.w_hydro, o.w_asperity, o.q_convection, o.q_conduction, o.peclet, o.p_max, o.p_asperity_max, o.power_loss, o.p_back] {
                assert!(v.is_finite());
            }
            assert!(o.h_min >= 0.0);
            assert!(o.power_loss >= 0.0);
            if !o.lift_off {
                assert!(((o.w_hydro + o.w_asperity - o.f_net) / o.f_net).abs() < 1e-6, "balance at {} deg", theta.to_degrees());
            }
            total += o.iterations;
        }
        assert!(total as f64 / (n as f64) < 20.0);
    }

    #[test]
    fn dead_centre_is_finite_and_carried_by_asperities() {
        // Heavy load (interference branch) and tension only (positive-film branch).
        for &(pg, interference) in &[(30e5, true), (1.01325e5, false)] {
            let o = evaluate(&RingParams::default(), &RingInputs { u: 0.0, s: 0.0, p_gas: pg, a: 0.0 }, None);
            assert!(o.h_min.is_finite() && o.h_min > 0.0 && o.w_hydro == 0.0 && !o.lift_off);
            assert_eq!(o.h_nominal < 0.0, interference, "h_nominal {}", o.h_nominal);
            assert_eq!(o.p_max, 0.0);
            assert!(((o.w_asperity - o.f_net) / o.f_net).abs() < 1e-8, "{} vs {}", o.w_asperity, o.f_net);
            assert_eq!(o.friction, 0.0);
            assert_eq!(o.delta_t, 0.0);
            assert!(o.converged);
        }
    }

    #[test]
    fn negative_net_load_lifts_the_ring_off() {
        // Thesis back pressure: chamber below crankcase pressure while moving up:
        // net load 65 - 1e5 * 3e-3 * 0.232 < 0.
        let o = evaluate(&RingParams { back_pressure: BackPressure::PistonSpeed, ..RingParams::default() }, &RingInputs { u: 3.0, s: 0.01, p_gas: 0.0, a: 0.0 }, None);
        assert!(o.f_net < 0.0);
        assert!(o.lift_off && o.h_nominal == RingParams::default().h_lift);
        // With the flank model the crankcase pressure below lifts the ring to the upper
        // flank: tension only behind it, no lift-off.
        let f = evaluate(&RingParams::default(), &RingInputs { u: 3.0, s: 0.01, p_gas: 0.0, a: 0.0 }, None);
        assert!(!f.on_lower_flank && f.f_net == 65.0 && !f.lift_off);
        assert!(o.friction.is_finite() && o.friction <= 0.0);
    }

    #[test]
    fn back_pressure_switches_with_the_direction_of_motion() {
        let p = RingParams::default();
        let up = net_load(&p, &RingInputs { u: 1.0, s: 0.0, p_gas: 30e5, a: 0.0 });
        let down = net_load(&p, &RingInputs { u: -1.0, s: 0.0, p_gas: 30e5, a: 0.0 });
        assert!((down - 65.0).abs() < 1e-12);
        assert!((up - (65.0 + (30e5 - 1.01325e5) * 3e-3 * 2.0 * PI * 0.037)).abs() < 1e-9);
    }

    #[test]
    fn squeeze_option_adds_load_on_approach() {
        // With squeeze on and a previous film thicker than the new one, the approach
        // carries part of the load: the film falls less than without squeeze.
        let mut p = iso();
        let i = RingInputs { u: 2.0, s: 0.05, p_gas: 20e5, a: 0.0 };
        let h0 = evaluate(&p, &i, None).h_min;
        p.squeeze = true;
        let hist = SqueezeHistory { h_prev: 3.0 * h0, dt: 1e-4 };
        let o = evaluate(&p, &i, Some(hist));
        assert!(o.h_min > h0 && o.h_min < 3.0 * h0 && o.squeeze_velocity < 0.0);
    }

    #[test]
    fn synthetic_cycle_is_plausible() {
        // Slider crank: s = 0 at TDC, 2r at BDC; u = 0 at both; peak pressure 30-40 bar after TDC.
        let (u0, s0, _) = synthetic_cycle_point(0.0);
        let (u1, s1, _) = synthetic_cycle_point(PI);
        assert!(s0.abs() < 1e-12 && (s1 - 0.111125).abs() < 1e-12 && u0.abs() < 1e-9 && u1.abs() < 1e-9);
        let (peak_deg, peak) = (0..720).map(|k| (k as f64 - 360.0, synthetic_cycle_point((k as f64 - 360.0).to_radians()).2)).fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        assert!(peak > 30e5 && peak < 42e5 && peak_deg > 3.0 && peak_deg < 20.0, "{peak} at {peak_deg}");
    }

    #[test]
    fn tabulated_film_state_is_the_direct_solve_over_the_cycle() {
        // The steady film state of every evaluation comes from the SteadyTable
        // (exit, peak pressure, load, and the Newtonian friction); recomputed by a
        // direct average-flow solve at the evaluated film and viscosity and the
        // friction integral over it, the viscous friction agrees to 1e-6 and the
        // peak film pressure to 5e-4 (the table's stated bounds), over a cycle.
        let p = RingParams::default();
        let c = face_contact(&p);
        let mut n = 0;
        for k in 0..720 {
            let i = synthetic_cycle_inputs((k as f64 - 360.0).to_radians());
            let o = evaluate(&p, &i, None);
            if i.u == 0.0 || o.lift_off {
                continue;
            }
            let sol = c.solve(o.viscosity, i.u, o.h_nominal, 0.0);
            let visc = p.circumference() * c.shear_force_per_width(&sol, p.shear == ShearModel::EyringSwitch, p.boundary.tau0);
            assert!((o.friction_viscous.abs() - visc).abs() <= 1e-6 * visc, "{} deg: {} vs {visc}", k - 360, o.friction_viscous);
            assert!((o.p_max - sol.p_max).abs() <= 5e-4 * sol.p_max, "{} deg: p_max {} vs {}", k - 360, o.p_max, sol.p_max);
            n += 1;
        }
        assert!(n > 700, "{n}");
    }

    #[test]
    fn friction_table_gives_way_to_the_eyring_integral_where_the_switch_acts() {
        // The tabulated steady friction is Newtonian. With tau0 = 2e4 Pa (a hundredth of
        // the E6 value) the Couette stress exceeds tau0 near the minimum over much of the
        // cycle: the viscous friction must then be the Eyring integral over the solved
        // film (to the table's 1e-6 of the solution), visibly below the Newtonian one.
        let mut p = RingParams::default();
        p.boundary.tau0 = 2e4;
        let c = face_contact(&p);
        let lc = p.circumference();
        let mut switched = 0;
        for k in (0..720).step_by(5) {
            let i = synthetic_cycle_inputs((k as f64 - 360.0).to_radians());
            let o = evaluate(&p, &i, None);
            if i.u == 0.0 || o.lift_off {
                continue;
            }
            let sol = c.solve(o.viscosity, i.u, o.h_nominal, 0.0);
            let (eyring, newton) = (lc * c.shear_force_per_width(&sol, true, 2e4), lc * c.shear_force_per_width(&sol, false, 2e4));
            assert!((o.friction_viscous.abs() - eyring).abs() <= 1e-6 * eyring, "{} deg: {} vs Eyring {eyring}", k - 360, o.friction_viscous);
            if eyring < 0.99 * newton {
                switched += 1;
            }
        }
        assert!(switched > 40, "{switched}"); // 55 of the 144 points (measured)
    }

    #[test]
    fn results_do_not_depend_on_h_floor_or_the_output_sampling() {
        // A smooth film floored at h_floor follows the floor (1 nm -> 757 MPa, 10 nm -> 216 MPa).
        // The average flow model has no floor: h_floor 10x up or down changes no output bit,
        // at any crank angle (every 7 deg over the cycle, TDC included).
        let base = RingParams::default();
        for k in (0..720).step_by(7).chain([360]) {
            let i = synthetic_cycle_inputs(((k as f64) - 360.0).to_radians());
            let o = evaluate(&base, &i, None);
            for hf in [1e-10, 1e-8] {
                let v = evaluate(&RingParams { h_floor: hf, ..base.clone() }, &i, None);
                assert_eq!(o, v, "h_floor {hf} at {} deg", k - 360);
            }
            // The only other regularisation, the boundary-friction direction u/sqrt(u^2 + u_reg^2):
            // 10x smaller changes the friction by u_reg^2/(2 u^2) < 5e-7 where |u| > 1 m/s.
            if i.u.abs() > 1.0 {
                let v = evaluate(&RingParams { u_reg: 1e-4, ..base.clone() }, &i, None);
                assert!(((v.friction - o.friction) / o.friction).abs() < 1e-6, "u_reg at {} deg", k - 360);
                assert!(((v.h_min - o.h_min) / o.h_min).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn long_face_with_smooth_surfaces_is_the_thesis_smooth_film() {
        // Where the flow factors are 1 (H > 25: phi_x > 1 - 1e-6, sigma 0.05 um) and the face is 30 mm
        // long (inlet truncation a^2/(1.2 L^2) < 1e-3), the average flow film is the
        // smooth Reynolds film of the thesis model (Martin's load, infinite inlet) to 0.3 %.
        let mk = |film_model| {
            let mut p = RingParams { film_model, thermal_loop: false, height: 0.03, ..RingParams::default() };
            p.gt.sigma = 0.05e-6;
            p
        };
        for &(u, pg) in &[(12.0, 1.01325e5), (-10.0, 1.1e5), (2.0, 1.05e5)] {
            let i = RingInputs { u, s: 0.05, p_gas: pg, a: -1e3 * u.signum() };
            let (af, th) = (evaluate(&mk(FilmModel::AverageFlow), &i, None), evaluate(&mk(FilmModel::Thesis), &i, None));
            assert_eq!(af.f_net, th.f_net);
            assert!(af.lambda > 25.0, "lambda {}", af.lambda);
            assert!(((af.h_nominal - th.h_nominal) / th.h_nominal).abs() < 3e-3, "u {u}: {} vs {}", af.h_nominal, th.h_nominal);
            assert!(((af.p_max - th.p_max) / th.p_max).abs() < 5e-3, "u {u}: p_max {} vs {}", af.p_max, th.p_max);
        }
    }

    #[test]
    fn newton_balance_is_the_bisection_root_of_the_tabulated_load() {
        // Independent value: the root of the same tabulated load (the steady film's
        // eta |u| W_1 and the asperity load, at h = sigma sinh y) by 200 bisections in
        // y from [asinh(-6), asinh(h_lift / sigma)], for the viscosities, speeds and
        // net loads of the synthetic cycle (both flanks' loads) and three viscosities
        // each: the balance (Newton from the cold start) agrees to round-off, far
        // inside the 1e-11 in y the Brent balance it replaced was solved to.
        let p = RingParams::default();
        let t = ring_tables(&p);
        let (lc, sigma) = (p.circumference(), p.gt.sigma);
        let mut worst = 0.0f64;
        let mut n = 0;
        for k in (0..720).step_by(3) {
            let i = synthetic_cycle_inputs((k as f64 - 360.0).to_radians());
            if i.u == 0.0 {
                continue;
            }
            for f_net in [p.tension, p.tension + (i.p_gas - p.p_below).max(0.0) * p.height * lc] {
                for eta in [4e-3, 8e-3, 2e-2] {
                    let (h, lift) = solve_film_average_flow(&p, eta, i.u, f_net, None);
                    if lift {
                        continue;
                    }
                    let load = |y: f64| lc * eta * i.u.abs() * t.steady.load1_asinh(y).unwrap() + t.asperity.eval_asinh(y).unwrap_or(0.0);
                    let (mut lo, mut hi) = ((-6.0f64).asinh(), t.y_lift);
                    for _ in 0..200 {
                        let m = 0.5 * (lo + hi);
                        if load(m) > f_net { lo = m } else { hi = m }
                    }
                    let y_newton = (h / sigma).asinh();
                    worst = worst.max((y_newton - 0.5 * (lo + hi)).abs());
                    n += 1;
                }
            }
        }
        eprintln!("Newton balance against bisection: worst {worst:.2e} in y over {n} balances");
        assert!(n > 1000, "{n}");
        assert!(worst < 1.5e-14, "{worst:e}"); // measured 4.9e-15
    }

    #[test]
    fn thermal_loop_is_the_fixed_point_of_the_film_and_temperature() {
        // Independent check of a converged evaluation: at its film and contact
        // temperature, the heat balance T_c = T_in + k_r dT(eta(T_c), h) holds (the
        // loop's fixed point, to its film tolerance), and the film balances the net
        // load with the viscosity of T_c (to round-off: Newton's root).
        let p = RingParams::default();
        let mut worst = [0.0f64; 2];
        for k in (0..720).step_by(5) {
            let i = synthetic_cycle_inputs((k as f64 - 360.0).to_radians());
            let o = evaluate(&p, &i, None);
            if o.lift_off || i.u == 0.0 {
                continue;
            }
            assert!(o.converged);
            let t = ring_tables(&p);
            let g = o.t_inlet + p.relaxation * loop_rise(&p, Some(t.as_ref()), o.viscosity, i.u, o.h_nominal, 0.0);
            worst[0] = worst[0].max((g - o.t_contact).abs() / (o.t_contact - o.t_inlet).max(1e-3));
            worst[1] = worst[1].max(((o.w_hydro + o.w_asperity - o.f_net) / o.f_net).abs());
        }
        eprintln!("thermal loop fixed point: worst {:.2e} of the rise, balance {:.2e}", worst[0], worst[1]);
        assert!(worst[0] < 6e-9, "{worst:?}"); // measured 1.8e-9 (the loop stops on the film's change, 1e-6)
        assert!(worst[1] < 9e-15, "{worst:?}"); // measured 3.0e-15
    }

    #[test]
    fn at_rest_the_asperities_carry_the_load_alone() {
        // u = 0: no film pressure; the nominal separation is the root of the Greenwood-Tripp
        // profile load alone (independent bisection here), for light and heavy loads.
        let p = RingParams::default();
        for pg in [1.01325e5, 10e5, 30e5, 200e5] {
            let o = evaluate(&p, &RingInputs { u: 0.0, s: 0.0, p_gas: pg, a: 0.0 }, None);
            let w = |h: f64| p.gt.load_profile(h, p.face_radius, 0.5 * p.height, p.circumference());
            let (mut lo, mut hi) = (-50.0 * p.gt.sigma, 12.0 * p.gt.sigma);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if w(m) > o.f_net { lo = m } else { hi = m }
            }
            assert!((o.h_nominal - 0.5 * (lo + hi)).abs() < 1e-12 * p.gt.sigma + 1e-15, "p_gas {pg}: {} vs {}", o.h_nominal, 0.5 * (lo + hi));
            assert_eq!(o.w_hydro, 0.0);
            assert_eq!(o.p_max, 0.0);
            assert!(o.p_asperity_max > 0.0 && o.h_min > 0.0);
        }
    }

    #[test]
    fn no_nan_and_a_non_negative_mean_gap_for_any_finite_input() {
        // Fuzz grid: dead centres, creeping and absurd speeds, vacuum to 10 kbar, huge accelerations.
        let p = RingParams::default();
        let mut n = 0;
        for u in [0.0, 1e-9, -1e-9, 0.2, -0.2, 15.0, -15.0, 1e3, -1e3] {
            for pg in [0.0, 0.5e5, 1.01325e5, 30e5, 1e8, 1e9] {
                for a in [0.0, 5e3, -5e3, 1e7, -1e7] {
                    for s in [0.0, 0.05, 0.2] {
                        let o = evaluate(&p, &RingInputs { u, s, p_gas: pg, a }, None);
                        for v in [o.friction, o.h_min, o.h_nominal, o.t_contact, o.viscosity, o.w_hydro, o.w_asperity, o.f_net, o.q_viscous, o.q_generated, o.q_convection, o.q_conduction, o.peclet, o.p_max, o.p_asperity_max, o.power_loss, o.lambda, o.p_back, o.f_axial] {
                            assert!(v.is_finite(), "u {u} p {pg} a {a} s {s}: {o:?}");
                        }
                        assert!(o.h_min >= 0.0 && o.power_loss >= 0.0, "u {u} p {pg} a {a}: {o:?}");
                        n += 1;
                    }
                }
            }
        }
        assert_eq!(n, 9 * 6 * 5 * 3);
    }

    #[test]
    fn flank_follows_the_axial_force_balance() {
        // Hand calculation (E6 ring, e6_data): A_ax = 2 pi 0.037 * 3.2e-3 = 7.4393e-4 m^2,
        // m = 0.0175195 kg. At u = 0 (no friction), a = -2000 m/s^2 (the piston decelerating
        // towards TDC): inertia -m a = +35.039 N up, weight 0.1719 N down, so the ring
        // leaves the lower flank unless p_gas - p_below > 34.867 / 7.4393e-4 = 46 869 Pa.
        let p = RingParams::default();
        let area = 2.0 * PI * 0.037 * 3.2e-3;
        assert!((axial_area(&p) - area).abs() < 1e-15 && (area - 7.4393e-4).abs() < 1e-8);
        let pb = p.p_below;
        for (dp, lower) in [(40_000.0, false), (46_000.0, false), (47_800.0, true), (60_000.0, true)] {
            let i = RingInputs { u: 0.0, s: 0.0, p_gas: pb + dp, a: -2000.0 };
            let o = evaluate(&p, &i, None);
            let fa = -dp * 7.4393e-4 + 0.0175195 * 2000.0 - 0.0175195 * 9.81;
            assert!((o.f_axial - fa).abs() < 1e-3, "{} vs {fa}", o.f_axial);
            assert_eq!(o.on_lower_flank, lower, "dp {dp}");
            assert_eq!(o.p_back, if lower { i.p_gas } else { pb });
            let f_net = 65.0 + if lower { dp * 3e-3 * 2.0 * PI * 0.037 } else { 0.0 };
            assert!((o.f_net - f_net).abs() < 1e-9, "{} vs {f_net}", o.f_net);
        }
        // Firing TDC region: 26 bar above the ring holds it on the lower flank (cylinder
        // pressure behind it) through the early power stroke, whatever the direction of
        // motion (the thesis rule dropped to tension only once u < 0).
        for deg in [-20.0, -1.0, 1.0, 20.0, 40.0] {
            let o = evaluate(&p, &synthetic_cycle_inputs(f64::to_radians(deg)), None);
            assert!(o.on_lower_flank && o.f_net > 500.0, "{deg} deg: {o:?}");
        }
        // With friction the chosen flank is consistent with N = f_axial + friction, or, when
        // neither flank is, the friction-free balance decided (documented rule).
        for k in 0..720 {
            let i = synthetic_cycle_inputs(((k as f64) - 360.0).to_radians());
            let o = evaluate(&p, &i, None);
            let n = o.f_axial + o.friction;
            let consistent = if o.on_lower_flank { n <= 0.0 } else { n > 0.0 };
            assert!(consistent || o.on_lower_flank == (o.f_axial <= 0.0), "{} deg", k - 360);
        }
    }

    #[test]
    fn thesis_options_reproduce_the_thesis_rule_for_the_back_pressure() {
        // back_pressure = piston_speed: chamber pressure behind the ring iff u >= 0 (thesis sec. 5.5.7).
        let p = thesis();
        let up = evaluate(&p, &RingInputs { u: 1.0, s: 0.0, p_gas: 30e5, a: 0.0 }, None);
        let down = evaluate(&p, &RingInputs { u: -1.0, s: 0.0, p_gas: 30e5, a: 0.0 }, None);
        assert!(up.on_lower_flank && !down.on_lower_flank && up.p_back == 30e5 && down.p_back == p.p_crankcase);
        assert_eq!(up.f_net, net_load(&p, &RingInputs { u: 1.0, s: 0.0, p_gas: 30e5, a: 0.0 }));
    }
}
