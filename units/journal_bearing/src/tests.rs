//! Tests of the short-bearing physics and of the unit shell. Each test says
//! where its expected values come from.

use crate::physics::{self, evaluate, BearingParams};
use crate::*;
use fmu_export::{Ctx, Store, Unit};
use std::f64::consts::PI;

fn e6() -> BearingParams {
    BearingParams::default()
}

/// E6 bearing with the asperity contact switched off (zeta*beta*sigma = 0), for
/// comparisons of the film alone at high eccentricity.
fn e6_film_only() -> BearingParams {
    let mut p = BearingParams::default();
    p.roughness.zeta_beta_sigma = 0.0;
    p
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Deterministic pseudo-random numbers in [0, 1) (xorshift), so tests are reproducible.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Brute-force film force: midpoint quadrature of max(p, 0) of the Ocvirk
/// pressure written in the *global* angle alpha (no line-of-centres frame, no
/// Sommerfeld substitution): h = c - x cos(alpha) - y sin(alpha),
/// p = (L^2/4 - z^2) * 3 eta / h^3 * (-omega dh/dalpha - 2 dh/dt) * c ... integrated over z analytically (L^3/6).
fn brute_force_force(p: &BearingParams, x: f64, y: f64, vx: f64, vy: f64, omega: f64, n: usize) -> (f64, f64) {
    let (r, l, eta) = (p.radius, p.length, p.viscosity);
    let c = p.clearance;
    let (mut fx, mut fy) = (0.0, 0.0);
    let da = 2.0 * PI / n as f64;
    for i in 0..n {
        let a = (i as f64 + 0.5) * da;
        let (s, co) = a.sin_cos();
        let h = c - x * co - y * s;
        let dh_da = x * s - y * co;
        let dh_dt = -vx * co - vy * s;
        // Short-bearing Reynolds: h^3 p_zz = 6 eta omega dh/dalpha + 12 eta dh/dt.
        let rhs = 6.0 * eta * omega * dh_da + 12.0 * eta * dh_dt;
        // p = -rhs / (2 h^3) (L^2/4 - z^2); integral over z of (L^2/4 - z^2) = L^3/6.
        let pz = (-rhs / (2.0 * h.powi(3))).max(0.0) * l.powi(3) / 6.0;
        // Pressure pushes the journal towards the bushing centre: -n.
        fx -= pz * co * r * da;
        fy -= pz * s * r * da;
    }
    (fx, fy)
}

#[test]
fn steady_load_components_and_attitude_match_closed_forms() {
    // Closed forms: docs/model.md section 5 / thesis eqs. 4.11-4.13 (Hamrock et al. 2004, ch. 15):
    // W_r = eta U L^3 eps^2 / (c^2 (1-eps^2)^2), W_t = pi eta U L^3 eps / (4 c^2 (1-eps^2)^1.5),
    // tan(phi) = pi sqrt(1-eps^2) / (4 eps).
    let p = e6_film_only();
    let omega = 1800.0 / 60.0 * 2.0 * PI;
    for eps in [0.01, 0.1, 0.3, 0.6, 0.8, 0.95, 0.99] {
        // Journal displaced along psi = -30 deg (any direction will do).
        let psi: f64 = -PI / 6.0;
        let (x, y) = (eps * p.clearance * psi.cos(), eps * p.clearance * psi.sin());
        let o = evaluate(&p, x, y, 0.0, 0.0, omega);
        let (wr, wt) = physics::steady_closed_form(&p, eps, omega);
        // Components along e_r (outwards) and e_t (ahead in rotation).
        let fr = o.fx * psi.cos() + o.fy * psi.sin();
        let ft = -o.fx * psi.sin() + o.fy * psi.cos();
        assert!(rel(-fr, wr) < 1e-10, "eps {eps}: F_r {fr} vs -{wr}");
        assert!(rel(ft, wt) < 1e-10, "eps {eps}: F_t {ft} vs {wt}");
        let phi = (PI * (1.0 - eps * eps).sqrt() / (4.0 * eps)).atan();
        assert!((o.attitude_angle - phi).abs() < 1e-10, "eps {eps}: attitude {} vs {phi}", o.attitude_angle);
        assert_eq!(o.asperity_load, 0.0);
    }
}

#[test]
fn sommerfeld_number_matches_short_bearing_formula() {
    // Thesis eq. 4.20 (short bearing, from 4.18-4.19):
    // S = (D/L)^2 (1-eps^2)^2 / (pi eps sqrt(pi^2 (1-eps^2) + 16 eps^2)).
    let p = e6();
    let d = 2.0 * p.radius;
    for eps in [0.1, 0.5, 0.9] {
        let o = evaluate(&p, 0.0, -eps * p.clearance, 0.0, 0.0, 150.0);
        let q = 1.0 - eps * eps;
        let s = (d / p.length).powi(2) * q * q / (PI * eps * (PI * PI * q + 16.0 * eps * eps).sqrt());
        assert!(rel(o.sommerfeld, s) < 1e-10, "eps {eps}: {} vs {s}", o.sommerfeld);
    }
}

#[test]
fn friction_torque_is_petroff_with_multiplier_and_opposes_rotation() {
    // Thesis eq. 4.15: |T| = 2 pi eta omega R^3 L / (c sqrt(1-eps^2)); against the rotation.
    let p = e6();
    for omega in [188.5, -120.0] {
        let eps: f64 = 0.5;
        let o = evaluate(&p, eps * p.clearance, 0.0, 0.0, 0.0, omega);
        let t = 2.0 * PI * p.viscosity * omega.abs() * p.radius.powi(3) * p.length / (p.clearance * (1.0 - eps * eps).sqrt());
        assert!(rel(o.torque.abs(), t) < 1e-12);
        assert!(o.torque * omega < 0.0, "torque must oppose omega");
        assert!(rel(o.power_loss, t * omega.abs()) < 1e-12);
        let w = o.fx.hypot(o.fy);
        assert!(rel(o.friction_coefficient, t / (p.radius * w)) < 1e-12);
    }
}

#[test]
fn pure_squeeze_matches_closed_form() {
    // Pure squeeze along the line of centres (omega = 0, psi_dot = 0), short
    // bearing, Guembel half film. Hamrock, Schmid & Jacobson, Fundamentals of
    // Fluid Film Lubrication (2004), short-journal squeeze film: full 2 pi film
    // W = pi eta R L^3 eps_dot (1 + 2 eps^2) / (c^2 (1 - eps^2)^2.5). With the
    // negative half dropped, direct integration of cos^2/(1+eps cos)^3 over
    // the positive region gives
    //  moving out (positive region around the minimum film, theta in (pi/2, 3pi/2)):
    //   W = eta R L^3 |eps_dot| / c^2 [(1+2eps^2)(pi/2 + asin eps) + 3 eps sqrt(1-eps^2)] / (1-eps^2)^2.5
    //  moving in (region around the maximum film, theta in (-pi/2, pi/2)):
    //   W = eta R L^3 |eps_dot| / c^2 [(1+2eps^2)(pi/2 - asin eps) - 3 eps sqrt(1-eps^2)] / (1-eps^2)^2.5
    // (the two halves add up to Hamrock's full-film value).
    let p = e6_film_only();
    let (r, l, c, eta) = (p.radius, p.length, p.clearance, p.viscosity);
    for eps in [0.0, 0.2, 0.5, 0.8, 0.95] {
        let eps_dot = 3.0; // 1/s
        let q: f64 = 1.0 - eps * eps;
        let pre = eta * r * l.powi(3) * eps_dot / (c * c) / q.powf(2.5);
        let out = pre * ((1.0 + 2.0 * eps * eps) * (PI / 2.0 + eps.asin()) + 3.0 * eps * q.sqrt());
        let inn = pre * ((1.0 + 2.0 * eps * eps) * (PI / 2.0 - eps.asin()) - 3.0 * eps * q.sqrt());
        let full = PI * eta * r * l.powi(3) * eps_dot * (1.0 + 2.0 * eps * eps) / (c * c * q.powf(2.5));
        assert!(rel(out + inn, full) < 1e-12);
        // journal on +X moving outwards (+vx) and inwards (-vx)
        let o = evaluate(&p, eps * c, 0.0, eps_dot * c, 0.0, 0.0);
        assert!(rel(-o.fx, out) < 1e-10, "eps {eps}: {} vs {}", -o.fx, out);
        assert!(o.fy.abs() < 1e-9 * out);
        let o = evaluate(&p, eps * c, 0.0, -eps_dot * c, 0.0, 0.0);
        assert!(rel(o.fx, inn) < 1e-10, "eps {eps}: {} vs {}", o.fx, inn);
        assert!(o.fy.abs() < 1e-9 * inn);
    }
}

#[test]
fn shifted_positive_region_matches_brute_force_quadrature() {
    // Independent check of the closed-form integration over the shifted pi
    // region: brute-force midpoint quadrature of max(p, 0) in the global angle.
    let p = e6();
    let c = p.clearance;
    let mut rng = Rng(0x9E3779B97F4A7C15);
    for _ in 0..25 {
        let eps = 0.85 * rng.next();
        let psi = 2.0 * PI * rng.next();
        let (x, y) = (eps * c * psi.cos(), eps * c * psi.sin());
        let vx = c * 400.0 * (rng.next() - 0.5);
        let vy = c * 400.0 * (rng.next() - 0.5);
        let omega = 400.0 * (rng.next() - 0.3);
        let o = evaluate(&p, x, y, vx, vy, omega);
        let (bx, by) = brute_force_force(&p, x, y, vx, vy, omega, 40_000);
        let scale = bx.hypot(by);
        assert!((o.fx - bx).abs() < 1e-6 * scale && (o.fy - by).abs() < 1e-6 * scale, "eps {eps}: ({}, {}) vs ({bx}, {by})", o.fx, o.fy);
    }
}

#[test]
fn rotating_the_state_rotates_the_force() {
    // Rotational invariance of the bearing (isotropic bushing): rotating position
    // and velocity by beta rotates (fx, fy) by beta and leaves the scalars unchanged.
    let p = e6();
    let c = p.clearance;
    let (x, y, vx, vy, omega) = (0.4 * c, -0.3 * c, 20.0 * c, 35.0 * c, 188.5);
    let o = evaluate(&p, x, y, vx, vy, omega);
    for beta in [0.3, 1.7, PI, -2.2] {
        let (s, co) = f64::sin_cos(beta);
        let rot = |a: f64, b: f64| (co * a - s * b, s * a + co * b);
        let (xr, yr) = rot(x, y);
        let (vxr, vyr) = rot(vx, vy);
        let or = evaluate(&p, xr, yr, vxr, vyr, omega);
        let (fxe, fye) = rot(o.fx, o.fy);
        let f = o.fx.hypot(o.fy);
        assert!((or.fx - fxe).abs() < 1e-10 * f && (or.fy - fye).abs() < 1e-10 * f);
        assert!(rel(or.torque, o.torque) < 1e-12);
        assert!((or.attitude_angle - o.attitude_angle).abs() < 1e-10);
        assert!(rel(or.eccentricity_ratio, o.eccentricity_ratio) < 1e-12);
    }
}

#[test]
fn film_never_does_positive_work_in_pure_squeeze() {
    // Energy: with omega = 0 the film is a pure damper. For the Guembel film,
    // F . v = -(c K / 2) int_pos (B cos - A sin)^2 / (1 + eps cos)^3 <= 0
    // (see physics module docs; K = eta R L^3 / (2 c^2)). Checked on random
    // positions and velocities, including whirl (tangential) velocities.
    let p = e6();
    let c = p.clearance;
    let mut rng = Rng(12345);
    for _ in 0..2000 {
        let eps = 0.99 * rng.next();
        let psi = 2.0 * PI * rng.next();
        let vx = c * 1000.0 * (rng.next() - 0.5);
        let vy = c * 1000.0 * (rng.next() - 0.5);
        let o = evaluate(&p, eps * c * psi.cos(), eps * c * psi.sin(), vx, vy, 0.0);
        let power = o.fx * vx + o.fy * vy;
        let scale = o.fx.hypot(o.fy) * vx.hypot(vy);
        assert!(power <= 1e-12 * scale, "positive work {power} at eps {eps}");
        assert!(power < 0.0 || scale == 0.0);
    }
}

#[test]
fn contact_near_and_beyond_eps_one_stays_finite_and_is_reported() {
    // Greenwood-Tripp asperity contact (physics docs): no contact while the
    // minimum film exceeds 8 sigma, asperity load growing monotonically as the
    // film closes and beyond eps = 1 (interference), all outputs finite.
    let p = e6();
    let c = p.clearance;
    let omega = 188.5;
    let mut last_asp = 0.0;
    let mut last_f = 0.0;
    for k in 0..=60 {
        let eps = 0.9 + 0.005 * k as f64; // 0.9 .. 1.2
        let o = evaluate(&p, 0.0, -eps * c, 0.0, 0.0, omega);
        for v in [o.fx, o.fy, o.torque, o.h_min, o.attitude_angle, o.friction_coefficient, o.power_loss, o.sommerfeld, o.asperity_load] {
            assert!(v.is_finite(), "eps {eps}: non-finite output");
        }
        let h_min = c * (1.0 - eps);
        if h_min > 8.0 * p.roughness.sigma {
            assert_eq!(o.asperity_load, 0.0, "eps {eps}");
        }
        if h_min < 1.0 * p.roughness.sigma {
            assert!(o.asperity_load > 0.0, "eps {eps}: contact must be active");
        }
        assert!(o.asperity_load >= last_asp, "eps {eps}: asperity load must grow as the film closes");
        let f = o.fx.hypot(o.fy);
        assert!(f >= last_f * (1.0 - 1e-12), "eps {eps}: total force must not drop");
        last_asp = o.asperity_load;
        last_f = f;
    }
    // Beyond eps = 1 the asperities push the journal back towards the centre (+Y here).
    let o = evaluate(&p, 0.0, -1.1 * c, 0.0, 0.0, 0.0);
    assert!(o.fy > 0.0 && o.asperity_load > 0.0 && o.h_min < 0.0);
}

#[test]
fn vogel_viscosity_matches_the_law() {
    // docs/model.md section 2: ln(eta[cP]) = -1.845 + 700.81 / (T - 203); at 100 C:
    // 700.81 / 170.15 = 4.11878, exp(2.27378) = 9.717 cP.
    let eta = physics::vogel_viscosity(373.15);
    assert!(rel(eta, 9.717e-3) < 1e-3, "{eta}");
    // Viscosity falls with temperature and stays finite at the clamp.
    assert!(physics::vogel_viscosity(353.15) > eta && physics::vogel_viscosity(100.0).is_finite());
}

// ----- unit shell -----

fn store() -> Store {
    Store::from_spec(&JournalBearingUnit::spec())
}

#[test]
fn spec_is_valid_and_has_the_interface() {
    let spec = JournalBearingUnit::spec();
    fmu_export::testing::check_spec(&spec).unwrap();
    for name in ["x", "y", "vx", "vy", "omega", "radius", "length", "clearance", "viscosity", "fx", "fy", "torque", "eccentricity_ratio", "h_min", "attitude_angle", "friction_coefficient", "power_loss", "sommerfeld", "asperity_load"] {
        assert!(spec.find(name).is_some(), "{name} missing");
    }
    assert!(spec.capabilities.provides_directional_derivative);
}

#[test]
fn non_physical_parameters_are_refused() {
    // Zero or negative clearance, length or viscosity refused at initialization.
    for (vr, v) in [(CLEARANCE, 0.0), (CLEARANCE, -1e-6), (LENGTH, 0.0), (VISCOSITY, -0.01), (RADIUS, 0.0), (CLEARANCE, 0.05), (SIGMA, 0.0)] {
        let mut s = store();
        s.set_real(vr, v);
        let r = JournalBearingUnit::new(&s, &mut Ctx::new("t"));
        assert!(matches!(r, Err(UnitError::Parameter { .. })), "value {v} accepted");
    }
    assert!(JournalBearingUnit::new(&store(), &mut Ctx::new("t")).is_ok());
}

#[test]
fn unit_outputs_equal_physics_and_vogel_switch_works() {
    let mut s = store();
    let mut ctx = Ctx::new("t");
    s.set_real(X, 5e-6);
    s.set_real(Y, -12e-6);
    s.set_real(VX, 1e-3);
    s.set_real(OMEGA, 188.5);
    let mut u = JournalBearingUnit::new(&s, &mut ctx).unwrap();
    u.compute_outputs(0.0, &mut s, &mut ctx).unwrap();
    let o = evaluate(&e6(), 5e-6, -12e-6, 1e-3, 0.0, 188.5);
    assert_eq!(s.real(FX), o.fx);
    assert_eq!(s.real(TORQUE), o.torque);
    // Vogel on: viscosity from oil_temperature, forces scale with it (linear in eta).
    s.set_boolean(USE_VOGEL, true);
    s.set_real(OIL_TEMPERATURE, 373.15);
    let mut u = JournalBearingUnit::new(&s, &mut ctx).unwrap();
    u.compute_outputs(0.0, &mut s, &mut ctx).unwrap();
    let eta = physics::vogel_viscosity(373.15);
    assert_eq!(s.real(VISCOSITY_USED), eta);
    assert!(rel(s.real(FX), o.fx * eta / 0.018) < 1e-12);
    // State round trip through postcard (FMU state serialization).
    let bytes = postcard::to_allocvec(&u).unwrap();
    let back: JournalBearingUnit = postcard::from_bytes(&bytes).unwrap();
    assert_eq!(back.params, u.params);
}

#[test]
fn do_step_evaluates_at_the_step_end() {
    // Inputs with a derivative: the outputs of do_step are those of the
    // inputs extrapolated to t + h (Store::input_at).
    let mut s = store();
    let mut ctx = Ctx::new("t");
    s.set_real(Y, -10e-6);
    s.set_real(OMEGA, 188.5);
    s.set_input_derivative(Y, 1, -1e-3);
    let mut u = JournalBearingUnit::new(&s, &mut ctx).unwrap();
    u.do_step(0.0, 2e-3, &mut s, &mut ctx).unwrap();
    let o = evaluate(&e6(), 0.0, -12e-6, 0.0, 0.0, 188.5);
    assert!(rel(s.real(FY), o.fy) < 1e-12);
}

#[test]
fn directional_derivatives_give_film_stiffness_and_damping() {
    // At the bushing centre the short film is linear: damping
    // dF/dv = -(pi/2) eta R L^3 / c^3 (half film, from the pure-squeeze closed
    // form at eps = 0) in every direction, and cross-coupled stiffness
    // dfy/dx = pi eta omega R L^3 / (4 c^3) (from W_t for eps -> 0).
    let p = e6();
    let (r, l, c, eta) = (p.radius, p.length, p.clearance, p.viscosity);
    let omega = 188.5;
    let mut s = store();
    let mut ctx = Ctx::new("t");
    s.set_real(OMEGA, omega);
    let mut u = JournalBearingUnit::new(&s, &mut ctx).unwrap();
    let mut out = [0.0; 2];
    u.directional_derivative(0.0, &mut s, &[FX, FY], &[VX], &[1.0], &mut out, &mut ctx).unwrap();
    let d = PI / 2.0 * eta * r * l.powi(3) / c.powi(3);
    assert!(rel(out[0], -d) < 1e-6 && out[1].abs() < 1e-6 * d, "{out:?} vs {}", -d);
    u.directional_derivative(0.0, &mut s, &[FX, FY], &[X], &[1.0], &mut out, &mut ctx).unwrap();
    let k = PI * eta * omega * r * l.powi(3) / (4.0 * c.powi(3));
    assert!(rel(out[1], k) < 1e-4 && out[0].abs() < 1e-4 * k, "{out:?} vs {k}");

    // Off-centre: agrees with the generic finite-difference helper of fmu-export.
    s.set_real(X, 8e-6);
    s.set_real(Y, -15e-6);
    s.set_real(VX, 2e-3);
    s.set_real(VY, -1e-3);
    let knowns = [X, Y, VX, VY];
    let seed = [1.0, 0.5, 3e3, -2e3];
    let mut a = [0.0; 2];
    let mut b = [0.0; 2];
    u.directional_derivative(0.0, &mut s, &[FX, FY], &knowns, &seed, &mut a, &mut ctx).unwrap();
    fmu_export::finite_difference_directional_derivative(&mut u, 0.0, &mut s, &[FX, FY], &knowns, &seed, &mut b, &mut ctx).unwrap();
    for i in 0..2 {
        assert!(rel(a[i], b[i]) < 1e-4, "{a:?} vs {b:?}");
    }
    // Not an input: refused.
    assert!(u.directional_derivative(0.0, &mut s, &[FX], &[RADIUS], &[1.0], &mut out, &mut ctx).is_err());
}

// ----- exact film stiffness and damping -----

/// Fourth-order central difference `[f(-2h) - 8 f(-h) + 8 f(h) - f(2h)] / (12 h)`.
fn d4(f: impl Fn(f64) -> (f64, f64), h: f64) -> (f64, f64) {
    let (m2, m1, p1, p2) = (f(-2.0 * h), f(-h), f(h), f(2.0 * h));
    ((m2.0 - 8.0 * m1.0 + 8.0 * p1.0 - p2.0) / (12.0 * h), (m2.1 - 8.0 * m1.1 + 8.0 * p1.1 - p2.1) / (12.0 * h))
}

#[test]
fn film_partials_match_differences_of_the_closed_form() {
    // The exact partials (a, b, eps) of the short-bearing force against
    // fourth-order differences of short_bearing_film_force itself.
    let mut rng = Rng(0xB0A7);
    for _ in 0..200 {
        let eps = 0.02 + 0.95 * rng.next();
        let a = 400.0 * (rng.next() - 0.5);
        let b = 400.0 * (rng.next() - 0.5);
        let (dr, dt) = physics::short_bearing_film_partials(1.0, eps, a, b);
        let s = a.hypot(b);
        let num = [
            d4(|h| physics::short_bearing_film_force(1.0, eps, a + h, b), 1e-4 * s),
            d4(|h| physics::short_bearing_film_force(1.0, eps, a, b + h), 1e-4 * s),
            d4(|h| physics::short_bearing_film_force(1.0, eps + h, a, b), 1e-4 * (1.0 - eps).min(eps)),
        ];
        for i in 0..3 {
            let scale = num[i].0.hypot(num[i].1);
            assert!((dr[i] - num[i].0).abs() < 1e-7 * scale && (dt[i] - num[i].1).abs() < 1e-7 * scale, "eps {eps} a {a} b {b} i {i}: ({}, {}) vs {:?}", dr[i], dt[i], num[i]);
        }
    }
}

/// Rows (fx, fy) of d(fx, fy)/d(x, y, vx, vy, omega) by fourth-order differences of `evaluate`.
fn jacobian_by_differences(p: &BearingParams, u: [f64; 5]) -> [[f64; 5]; 2] {
    let c = p.clearance;
    let e = u[0].hypot(u[1]);
    // Position step: 1e-4 of the local film scale (but not below 4 sigma: round-off against the 1e9 N film force at the clamp).
    let hp = 1e-4 * (c - e).abs().max(4.0 * p.roughness.sigma).min(e);
    let hv = 1e-4 * c * u[4].abs().max(1.0);
    let steps = [hp, hp, hv, hv, 1e-4 * u[4].abs().max(1.0)];
    let mut jac = [[0.0; 5]; 2];
    for i in 0..5 {
        let (dx, dy) = d4(
            |h| {
                let mut v = u;
                v[i] += h;
                let o = evaluate(p, v[0], v[1], v[2], v[3], v[4]);
                (o.fx, o.fy)
            },
            steps[i],
        );
        jac[0][i] = dx;
        jac[1][i] = dy;
    }
    jac
}

#[test]
fn analytic_force_jacobian_matches_finite_differences() {
    // Away from eps = 0 and from the film clamp (eps_f = 0.999): each column of the
    // exact Jacobian agrees with fourth-order differences of the force to 1e-6
    // of its norm; random whirl states, and states in asperity contact (eps 0.9-0.99)
    // and in interference with the film frozen at the clamp (eps 1.01-1.1). There the
    // film force is about 1e9 N while its velocity derivative times any usable step is
    // 1e-2 .. 1e2 N: the differences themselves lose digits (round-off and truncation
    // trade off at about 1e-5), so the velocity and speed columns are checked to 1e-4
    // there; the position columns (rotation of the frozen film, asperity) to 1e-6.
    let p = e6();
    let c = p.clearance;
    let mut rng = Rng(0x51DE);
    for n in 0..120 {
        let eps = match n % 3 {
            0 => 0.05 + 0.85 * rng.next(),
            1 => 0.9 + 0.09 * rng.next(),
            _ => 1.01 + 0.09 * rng.next(),
        };
        let psi = 2.0 * PI * rng.next();
        let omega = 400.0 * (rng.next() - 0.3);
        let u = [eps * c * psi.cos(), eps * c * psi.sin(), c * 300.0 * (rng.next() - 0.5), c * 300.0 * (rng.next() - 0.5), omega];
        let jac = physics::force_jacobian(&p, u[0], u[1], u[2], u[3], u[4]).expect("off-centre, moving journal");
        let num = jacobian_by_differences(&p, u);
        for i in 0..5 {
            let scale = num[0][i].hypot(num[1][i]);
            let err = (jac[0][i] - num[0][i]).hypot(jac[1][i] - num[1][i]);
            let tol = if eps > 1.0 && i >= 2 { 1e-4 } else { 1e-6 };
            assert!(err <= tol * scale, "eps {eps} input {i}: ({}, {}) vs ({}, {})", jac[0][i], jac[1][i], num[0][i], num[1][i]);
        }
    }
}

#[test]
fn static_stiffness_along_the_line_of_centres_is_the_derivative_of_the_closed_form() {
    // Journal at rest in the line-of-centres frame (v = 0): moving it radially by de
    // changes the force by d(W_r, W_t)/d eps / c, from the steady closed forms
    // (thesis eqs. 4.11-4.12): W_r = C1 eps^2/q^2, W_t = C2 eps/q^1.5, q = 1 - eps^2:
    // dW_r/deps = C1 (2 eps/q^2 + 4 eps^3/q^3), dW_t/deps = C2 (1/q^1.5 + 3 eps^2/q^2.5).
    let p = e6_film_only();
    let (r, l, c, eta) = (p.radius, p.length, p.clearance, p.viscosity);
    let omega = 1800.0 / 60.0 * 2.0 * PI;
    let (c1, c2) = (eta * omega * r * l.powi(3) / (c * c), PI * eta * omega * r * l.powi(3) / (4.0 * c * c));
    for eps in [0.1, 0.3, 0.6, 0.8, 0.95] {
        let q: f64 = 1.0 - eps * eps;
        let (dwr, dwt) = (c1 * (2.0 * eps / (q * q) + 4.0 * eps.powi(3) / q.powi(3)), c2 * (1.0 / q.powf(1.5) + 3.0 * eps * eps / q.powf(2.5)));
        // Journal on -Y (psi = -pi/2): e_r = -Y, e_t = +X. F_r = -W_r, F_t = W_t.
        let jac = physics::force_jacobian(&p, 0.0, -eps * c, 0.0, 0.0, omega).unwrap();
        // d/d(-y): column 1 with a minus sign; (fx, fy) = (F_t, -F_r).
        let (dfx, dfy) = (-jac[0][1], -jac[1][1]);
        assert!(rel(dfx, dwt / c) < 1e-10, "eps {eps}: dF_t/de {dfx} vs {}", dwt / c);
        assert!(rel(dfy, dwr / c) < 1e-10, "eps {eps}: -dF_r/de {dfy} vs {}", dwr / c);
        // Along e_t (here +X) at fixed eps the force turns with the line of centres:
        // d(fx, fy)/dx = (fy, -fx)... i.e. dF/dpsi / e with F rotating by dpsi.
        let o = evaluate(&p, 0.0, -eps * c, 0.0, 0.0, omega);
        let e = eps * c;
        assert!(rel(jac[0][0], -o.fy / e) < 1e-10 && rel(jac[1][0], o.fx / e) < 1e-10, "eps {eps}");
    }
}

#[test]
fn damping_near_the_centre_tends_to_the_concentric_value() {
    // Exact Jacobian at eps = 1e-6 (polar frame defined): the concentric squeeze
    // damping -(pi/2) eta R L^3 / c^3 (pure-squeeze closed form at eps = 0), to O(eps).
    let p = e6();
    let (r, l, c, eta) = (p.radius, p.length, p.clearance, p.viscosity);
    let jac = physics::force_jacobian(&p, 1e-6 * c, 0.0, 0.0, 0.0, 188.5).unwrap();
    let d = PI / 2.0 * eta * r * l.powi(3) / c.powi(3);
    assert!(rel(jac[0][2], -d) < 1e-5 && rel(jac[1][3], -d) < 1e-5, "{jac:?} vs {}", -d);
    // At the centre itself and for a journal at rest without rotation there is no Jacobian.
    assert!(physics::force_jacobian(&p, 0.0, 0.0, 1e-3, 0.0, 188.5).is_none());
    assert!(physics::force_jacobian(&p, 5e-6, 0.0, 0.0, 0.0, 0.0).is_none());
}

// ----- nothing computed twice: shared trigonometry and the unit's caches -----

/// The film force and partials as they were computed before they shared their
/// angles (two separate functions, each with its own arctangents, sines and
/// cosines; copied from the code before the change): the reference the shared
/// [`physics::ShortBearingFilm`] must equal to the bit.
fn separate_film_force_and_partials(k: f64, eps: f64, a: f64, b: f64) -> ((f64, f64), [f64; 3], [f64; 3]) {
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
        (k * (a * j_sc - b * j_cc), k * (a * j_ss - b * j_sc)),
        [k * j_sc, -k * j_cc, k * (a * dj_sc - b * dj_cc)],
        [k * j_ss, -k * j_sc, k * (a * dj_ss - b * dj_sc)],
    )
}

#[test]
fn shared_film_trigonometry_gives_the_separate_results_to_the_bit() {
    // Over random states in every quadrant of theta0 = atan2(b, a) (the
    // reduction of theta0 + pi is theta0 + pi - 2 pi, of theta0 itself none),
    // and the edge cases theta0 = pi, -pi/2, 0 and a = 0 or b = 0 exactly.
    let bits = |x: f64| x.to_bits();
    let check = |eps: f64, a: f64, b: f64| {
        let ((fr, ft), dr, dt) = separate_film_force_and_partials(3.7e3, eps, a, b);
        let film = physics::ShortBearingFilm::new(3.7e3, eps, a, b).expect("(a, b) != 0");
        let (gr, gt) = film.force();
        let (er, et) = film.partials();
        assert_eq!((bits(gr), bits(gt)), (bits(fr), bits(ft)), "force at eps {eps} a {a} b {b}");
        assert_eq!((er.map(bits), et.map(bits)), (dr.map(bits), dt.map(bits)), "partials at eps {eps} a {a} b {b}");
        assert_eq!(physics::short_bearing_film_force(3.7e3, eps, a, b), (gr, gt));
    };
    let mut rng = Rng(0x5EED);
    for _ in 0..20_000 {
        check(0.999 * rng.next(), 600.0 * (rng.next() - 0.5), 600.0 * (rng.next() - 0.5));
    }
    for (a, b) in [(-200.0, 0.0), (0.0, -50.0), (0.0, 50.0), (200.0, 0.0), (-1.0, -0.0), (1e-300, 1.0)] {
        for eps in [0.0, 0.3, 0.999] {
            check(eps, a, b);
        }
    }
    assert!(physics::ShortBearingFilm::new(1.0, 0.5, 0.0, 0.0).is_none());
    assert_eq!(physics::short_bearing_film_force(1.0, 0.5, 0.0, 0.0), (0.0, 0.0));
}

/// The four columns d(fx, fy)/d(x, y, vx, vy) of the unit at its store's inputs.
fn jacobian_columns(u: &mut JournalBearingUnit, s: &mut Store) -> [u64; 8] {
    let mut ctx = Ctx::new("t");
    let mut cols = [0u64; 8];
    for k in 0..4 {
        let mut seed = [0.0; 4];
        seed[k] = 1.0;
        let mut out = [0.0; 2];
        u.directional_derivative(0.0, s, &[FX, FY], &[X, Y, VX, VY], &seed, &mut out, &mut ctx).unwrap();
        (cols[2 * k], cols[2 * k + 1]) = (out[0].to_bits(), out[1].to_bits());
    }
    cols
}

fn set_kinematic_inputs(s: &mut Store, u: [f64; 5]) {
    for (vr, v) in [X, Y, VX, VY, OMEGA].into_iter().zip(u) {
        s.set_real(vr, v);
    }
}

#[test]
fn the_jacobian_from_the_kept_outputs_state_is_the_fresh_one_to_the_bit() {
    // Reference: the Jacobian of a unit that never computed outputs (no kept
    // state), and physics::force_jacobian itself. The kept state must serve the
    // inputs it is for and no others (inputs moved by one ulp in x, or the oil
    // temperature changed with Vogel on).
    let u0 = [6e-6, -14e-6, 2e-3, -1e-3, 188.5];
    for use_vogel in [false, true] {
        let mut s = store();
        s.set_boolean(USE_VOGEL, use_vogel);
        let mut ctx = Ctx::new("t");
        let mut unit = JournalBearingUnit::new(&s, &mut ctx).unwrap();
        set_kinematic_inputs(&mut s, u0);
        unit.compute_outputs(0.0, &mut s, &mut ctx).unwrap();
        let kept = jacobian_columns(&mut unit, &mut s);
        let mut fresh_unit = JournalBearingUnit::new(&s, &mut ctx).unwrap();
        assert_eq!(kept, jacobian_columns(&mut fresh_unit, &mut s));
        let p = unit.params.at_oil_temperature(s.real(OIL_TEMPERATURE));
        let j = physics::force_jacobian(&p, u0[0], u0[1], u0[2], u0[3], u0[4]).unwrap();
        let by_physics: Vec<u64> = (0..4).flat_map(|k| [j[0][k].to_bits(), j[1][k].to_bits()]).collect();
        assert_eq!(kept.to_vec(), by_physics);
        // Inputs changed after the outputs: the kept state is not for them.
        for (vr, v) in [(X, f64::from_bits(u0[0].to_bits() + 1)), (OIL_TEMPERATURE, 353.15)] {
            unit.compute_outputs(0.0, &mut s, &mut ctx).unwrap();
            s.set_real(vr, v);
            let after = jacobian_columns(&mut unit, &mut s);
            let mut fresh_unit = JournalBearingUnit::new(&s, &mut ctx).unwrap();
            assert_eq!(after, jacobian_columns(&mut fresh_unit, &mut s), "after {vr:?} changed (Vogel {use_vogel})");
        }
    }
}

#[test]
fn a_restore_keeps_the_live_jacobian_only_for_the_same_parameters() {
    // A rejected attempt: state saved, Jacobian asked, state restored, Jacobian
    // asked again at the same inputs; it must equal a fresh unit's, also when
    // the restored state comes from an instance with other parameters (a
    // deserialized state), whose Jacobian differs (clearance 10 % larger).
    let u0 = [6e-6, -14e-6, 2e-3, -1e-3, 188.5];
    let mut s = store();
    let mut ctx = Ctx::new("t");
    set_kinematic_inputs(&mut s, u0);
    let mut unit = JournalBearingUnit::new(&s, &mut ctx).unwrap();
    unit.compute_outputs(0.0, &mut s, &mut ctx).unwrap();
    let saved = unit.clone();
    let first = jacobian_columns(&mut unit, &mut s);
    unit.clone_from(&saved);
    assert_eq!(jacobian_columns(&mut unit, &mut s), first);
    let mut other_store = store();
    other_store.set_real(CLEARANCE, 1.1 * e6().clearance);
    let mut other = JournalBearingUnit::new(&other_store, &mut ctx).unwrap();
    set_kinematic_inputs(&mut other_store, u0);
    let other_fresh = jacobian_columns(&mut other, &mut other_store);
    assert_ne!(other_fresh, first);
    let other_saved = JournalBearingUnit::new(&other_store, &mut ctx).unwrap();
    unit.clone_from(&other_saved);
    assert_eq!(unit.params, other_saved.params);
    assert_eq!(jacobian_columns(&mut unit, &mut s), other_fresh);
}
