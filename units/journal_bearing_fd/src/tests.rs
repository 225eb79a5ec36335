//! Tests of the finite-width bearing and of its unit shell. Each test says
//! where its expected values come from; the short-bearing references are the
//! `journal_bearing` physics itself.

use crate::physics::{self, evaluate, evaluate_cold, FdParams, Field};
use crate::*;
use fmu_export::{Ctx, Store, Unit};
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// E6 bearing, asperity contact off (film alone).
fn film_only() -> FdParams {
    let mut p = FdParams::default();
    p.roughness.zeta_beta_sigma = 0.0;
    p
}

/// Same bearing with length `ld * D` and `n_z` scaled to keep the default cell aspect.
fn with_ld(ld: f64, n_theta: usize) -> FdParams {
    let mut p = film_only();
    p.length = ld * 2.0 * p.radius;
    p.n_theta = n_theta;
    // Default: 16 intervals over L/D = 2/3 with 72 nodes around; keep dz ~ R dtheta.
    let nz = ((ld / (2.0 / 3.0)) * 16.0 * n_theta as f64 / 72.0).round() as usize;
    p.n_z = nz.max(8).div_ceil(2) * 2;
    p
}

/// Steady load (W magnitude) and attitude angle of the journal at eps below
/// the centre, omega = 100 rad/s.
fn steady(p: &FdParams, eps: f64) -> (f64, f64, physics::BearingOutputs) {
    let o = evaluate_cold(p, 0.0, -eps * p.clearance, 0.0, 0.0, 100.0);
    (o.fx.hypot(o.fy), o.attitude_angle, o)
}

/// Ocvirk short bearing, Guembel: W and attitude, from `journal_bearing`'s
/// steady closed form (docs/model.md section 5, thesis eqs. 4.11-4.13).
fn short_closed_form(p: &FdParams, eps: f64, omega: f64) -> (f64, f64) {
    let (wr, wt) = journal_bearing::physics::steady_closed_form(p, eps, omega);
    (wr.hypot(wt), wt.atan2(wr))
}

/// Infinitely long bearing, Sommerfeld with the Reynolds (Swift-Stieber) exit
/// condition and the film starting at the maximum film (p(0) = 0), by direct
/// 1-D integration: h^3 dp/dtheta = 6 eta omega R^2 (h - h*), h* = h(theta2),
/// theta2 from p(theta2) = 0 (bisection). Hamrock et al. (2004) ch. 10 (long
/// journal bearing, Reynolds boundary condition). Returns (W per unit length, attitude).
fn long_bearing_reynolds(p: &FdParams, eps: f64, omega: f64) -> (f64, f64) {
    let n = 20_000;
    let h = |t: f64| 1.0 + eps * t.cos();
    // Dimensionless P (p = eta R^2 P / c^2): P' = 6 omega (H - H*) / H^3.
    let profile = |t2: f64| -> (f64, f64, f64) {
        let hs = h(t2);
        let dt = t2 / n as f64;
        let (mut pp, mut fr, mut ft) = (0.0, 0.0, 0.0);
        let f = |t: f64| 6.0 * omega * (h(t) - hs) / h(t).powi(3);
        for i in 0..n {
            let (t0, t1) = (i as f64 * dt, (i + 1) as f64 * dt);
            let p0 = pp;
            // Simpson step of P.
            pp += dt / 6.0 * (f(t0) + 4.0 * f(0.5 * (t0 + t1)) + f(t1));
            fr += 0.5 * dt * (p0 * t0.cos() + pp * t1.cos());
            ft += 0.5 * dt * (p0 * t0.sin() + pp * t1.sin());
        }
        (pp, fr, ft)
    };
    let (mut lo, mut hi) = (PI + 1e-9, 2.0 * PI - 1e-9);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if profile(mid).0 > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (_, fr, ft) = profile(0.5 * (lo + hi));
    let k = p.viscosity * p.radius.powi(3) / (p.clearance * p.clearance);
    let (fr, ft) = (k * fr, k * ft);
    (fr.hypot(ft), ft.atan2(-fr))
}

#[test]
fn grid_convergence_is_second_order() {
    // Observed order from three grids refined by 2 in both directions
    // (Roache, Verification and Validation in Computational Science, 1998):
    // p = log2((W1 - W2) / (W2 - W3)). Node-centred finite volumes are second
    // order; the free (cavitation) boundary may lower it somewhat.
    let mut w = Vec::new();
    for n in [36, 72, 144] {
        let mut p = with_ld(2.0 / 3.0, n);
        p.tolerance = 1e-11;
        w.push(steady(&p, 0.6).0);
    }
    let order = ((w[0] - w[1]) / (w[1] - w[2])).abs().log2();
    assert!(order > 1.6 && order < 2.6, "observed order {order}, loads {w:?}");
    // Richardson estimate of the default-grid (72 x 16) error: below 1 %.
    let exact = w[2] + (w[2] - w[1]) / (2f64.powf(order) - 1.0);
    assert!(rel(w[1], exact) < 0.01, "default grid error {}", rel(w[1], exact));
}

#[test]
fn short_bearing_limit() {
    // As L/D -> 0 the side-leakage term dominates and the Swift-Stieber
    // solution tends to the Ocvirk/Guembel short bearing (closed form above).
    let mut last = f64::INFINITY;
    for ld in [0.5, 0.25, 0.125, 0.0625] {
        let mut p = with_ld(ld, 72);
        p.n_z = 16;
        let (w, phi, _) = steady(&p, 0.6);
        let (ws, phis) = short_closed_form(&p, 0.6, 100.0);
        let err = rel(w, ws);
        assert!(w < ws, "finite bearing carries less than the short-bearing formula");
        assert!(err < last, "L/D {ld}: error {err} must shrink");
        last = err;
        if ld == 0.0625 {
            assert!(err < 0.01, "L/D {ld}: W {w} vs short {ws}");
            assert!((phi - phis).abs() < 0.01, "L/D {ld}: attitude {phi} vs {phis}");
        }
    }
    // Pure squeeze at L/D = 1/16 against the half-film short-bearing squeeze
    // (Hamrock et al. 2004, short journal squeeze film, negative half dropped:
    // W = eta R L^3 eps_dot / c^2 [(1+2eps^2)(pi/2 + asin eps) + 3 eps sqrt(1-eps^2)] / (1-eps^2)^2.5),
    // which `journal_bearing` evaluates in closed form.
    let mut p = with_ld(0.0625, 72);
    p.n_z = 16;
    let (eps, eps_dot): (f64, f64) = (0.5, 2.0);
    let o = evaluate_cold(&p, eps * p.clearance, 0.0, eps_dot * p.clearance, 0.0, 0.0);
    let w = -journal_bearing::physics::evaluate(&p, eps * p.clearance, 0.0, eps_dot * p.clearance, 0.0, 0.0).fx;
    assert!(rel(-o.fx, w) < 0.01, "squeeze {} vs {w}", -o.fx);
}

#[test]
fn long_bearing_limit() {
    // As L/D grows the film tends to the infinitely long bearing with the
    // Reynolds exit condition and the film starting at the maximum film
    // (1-D reference above); `inlet_at_max_film` imposes that start. (Without
    // a feed line the periodic long film has no pressure datum and tends to the
    // full-Sommerfeld solution instead, attitude 90 deg; see physics docs.)
    // The end leakage deficit of the load per unit length is O(D/L): it halves
    // when L/D doubles, and the Richardson limit 2 W(2L) - W(L) must match the
    // long-bearing value.
    let eps = 0.6;
    let mut w_per_l = Vec::new();
    let mut phis = Vec::new();
    let mut reference = (0.0, 0.0);
    for ld in [2.0, 4.0, 8.0, 16.0] {
        let mut p = with_ld(ld, 72);
        p.inlet_at_max_film = true;
        p.tolerance = 1e-9;
        let (w, phi, _) = steady(&p, eps);
        reference = long_bearing_reynolds(&p, eps, 100.0);
        w_per_l.push(w / p.length);
        phis.push(phi);
    }
    let (wl, phil) = reference;
    for k in 0..3 {
        let (d0, d1) = (1.0 - w_per_l[k] / wl, 1.0 - w_per_l[k + 1] / wl);
        assert!(d0 > 0.0 && d1 > 0.0, "finite bearing carries less than the long bearing");
        let ratio = d0 / d1;
        assert!(ratio > 1.7 && ratio < 2.3, "deficit ratio {ratio} (expected 2 for O(D/L))");
    }
    let extrapolated = 2.0 * w_per_l[3] - w_per_l[2];
    assert!(rel(extrapolated, wl) < 0.005, "Richardson limit {extrapolated} vs long bearing {wl}");
    assert!((phis[3] - phil).abs() < 0.5f64.to_radians(), "attitude {} vs {}", phis[3].to_degrees(), phil.to_degrees());
}

#[test]
fn finite_width_carries_less_than_both_limits_at_the_e6_length() {
    // README ("Swap a unit"): at the E6 bearing's L/D = 2/3 the finite-width film
    // carries less than both limit approximations, each of which drops one of the
    // two pressure-flow directions (a pressure flow that is dropped cannot relieve
    // the pressure: the solution of the full problem is the smaller one). Limits in
    // closed form: Ocvirk short bearing with Guembel cavitation (journal_bearing's
    // closed form) and the long bearing, half-Sommerfeld (Hamrock et al. 2004 ch. 10,
    // the README figure's curve: W_r = 12 eta U R^2 L eps^2 / (c^2 (2+eps^2)(1-eps^2)),
    // W_t = 6 pi eta U R^2 L eps / (c^2 (2+eps^2) sqrt(1-eps^2))), and the long
    // bearing with the Reynolds exit condition (1-D integration above) times L.
    // The unit on its default grid is within 1 % of the converged load (test
    // finite_bearing_matches_an_independent_converged_reynolds_solution), so it must
    // stay below each limit by more than 1 %, for both films (periodic and fed).
    let omega = 188.5;
    for feed in [false, true] {
        let mut p = film_only();
        p.inlet_at_max_film = feed;
        assert!((p.length / (2.0 * p.radius) - 2.0 / 3.0).abs() < 1e-12, "the E6 bearing is L/D = 2/3");
        let (r, l, c, eta) = (p.radius, p.length, p.clearance, p.viscosity);
        for k in 1..=19 {
            let eps = 0.05 * k as f64;
            let o = evaluate_cold(&p, 0.0, -eps * c, 0.0, 0.0, omega);
            let w = o.fx.hypot(o.fy);
            let (ws, _) = short_closed_form(&p, eps, omega);
            let kl = eta * omega * r * r * r * l / (c * c * (2.0 + eps * eps));
            let q = 1.0 - eps * eps;
            let w_half = (12.0 * kl * eps * eps / q).hypot(6.0 * PI * kl * eps / q.sqrt());
            let w_reynolds = long_bearing_reynolds(&p, eps, omega).0 * l;
            for (name, limit) in [("short", ws), ("long half-Sommerfeld", w_half), ("long Reynolds", w_reynolds)] {
                assert!(w * 1.01 < limit, "feed {feed} eps {eps}: finite {w} N vs {name} {limit} N");
            }
        }
    }
}

/// Independent reference solution of the same Reynolds problem, written
/// separately from the unit's solver. The steady film with the
/// Raimondi-Boyd boundary condition (`p = 0` along the line of maximum film,
/// Reynolds / Swift-Stieber cavitation `P >= 0`, ambient at the edges),
/// dimensionless as in the physics module docs with omega = 1:
/// `d/dtheta(H^3 P_theta) + d/dzeta(H^3 P_zeta) = -6 eps sin theta`, `H = 1 + eps cos theta`.
///
/// Computed another way than the unit: vertex-centred central differences
/// (`H^3` at a face as the mean of its two nodal values, the source sampled at
/// the node; the unit uses exact face values and cell averages on finite
/// volumes), the mid-plane symmetry by a mirrored ghost row, and projected SOR
/// (Christopherson 1941) instead of the active-set solver. Returns the
/// dimensionless load `|int int P (cos, sin) dtheta dzeta|` over the full
/// length (`W = eta omega R^4 / c^2` times it) and the attitude angle
/// `atan2(F_t, -F_r)` in the unit's convention. Both are second order in the
/// grid spacing (central differences, trapezoidal quadrature of a field that
/// is C1 at the Reynolds boundary).
/// With `feed = false` the film is fully periodic (the unit's default, no feed
/// line): node 0 is solved like the others.
fn independent_reynolds(ld: f64, eps: f64, n: usize, m: usize, feed: bool) -> (f64, f64) {
    let dt = 2.0 * PI / n as f64;
    // rows j = 0 (mid-plane) .. m (edge, P = 0); zeta = z / R, half length L / 2R = ld
    let dz = ld / m as f64;
    let h3: Vec<f64> = (0..n).map(|i| (1.0 + eps * (i as f64 * dt).cos()).powi(3)).collect();
    let f: Vec<f64> = (0..n).map(|i| -6.0 * eps * (i as f64 * dt).sin()).collect();
    let mut p = vec![0.0; n * m];
    let w_sor = 2.0 / (1.0 + (2.0 * PI / n as f64).min(PI / (2.0 * m as f64)));
    for sweep in 0..400_000 {
        let (mut change, mut pmax) = (0.0f64, 0.0f64);
        // with a feed line, node i = 0 holds P = 0
        for i in usize::from(feed)..n {
            let (ie, iw) = ((i + 1) % n, (i + n - 1) % n);
            let ae = 0.5 * (h3[i] + h3[ie]) / (dt * dt);
            let aw = 0.5 * (h3[i] + h3[iw]) / (dt * dt);
            let an = h3[i] / (dz * dz);
            let ap = ae + aw + 2.0 * an;
            for j in 0..m {
                let pn = if j + 1 < m { p[i * m + j + 1] } else { 0.0 };
                let ps = if j == 0 { p[i * m + 1] } else { p[i * m + j - 1] };
                let gs = (ae * p[ie * m + j] + aw * p[iw * m + j] + an * (pn + ps) - f[i]) / ap;
                let old = p[i * m + j];
                let new = (old + w_sor * (gs - old)).max(0.0);
                change = change.max((new - old).abs());
                pmax = pmax.max(new);
                p[i * m + j] = new;
            }
        }
        if sweep > 10 && change < 1e-13 * pmax {
            break;
        }
        assert!(sweep < 399_999, "reference PSOR did not converge: change {change:e} of {pmax:e}");
    }
    let (mut fr, mut ft) = (0.0, 0.0);
    for i in 0..n {
        let (st, ct) = (i as f64 * dt).sin_cos();
        for j in 0..m {
            // trapezoid over the half length, doubled: the mid-plane row counts once
            let w = if j == 0 { 1.0 } else { 2.0 } * dt * dz;
            fr += w * p[i * m + j] * ct;
            ft += w * p[i * m + j] * st;
        }
    }
    (fr.hypot(ft), ft.atan2(-fr))
}

/// Richardson extrapolation of second-order values on grids refined by 2
/// (Roache 1998): the limit `f3 + (f3 - f2) / 3` and the error bar of the
/// finest grid, `|f3 - f2| / 3`, which bounds the limit's own error (that is the
/// next order). The observed order `log2((f1 - f2) / (f2 - f3))` is returned so
/// that the caller can check the grids are in the asymptotic range.
fn richardson(f: [f64; 3]) -> (f64, f64, f64) {
    let order = ((f[0] - f[1]) / (f[1] - f[2])).abs().log2();
    (f[2] + (f[2] - f[1]) / 3.0, (f[2] - f[1]).abs() / 3.0, order)
}

/// The design points of the old Raimondi-Boyd comparison, L/D 1, 1/2, 1/4, and
/// the E6 bearing's L/D 2/3, at eps 0.2 .. 0.9.
const DESIGN_POINTS: [(f64, f64); 20] = [
    (2.0 / 3.0, 0.2),
    (2.0 / 3.0, 0.4),
    (2.0 / 3.0, 0.6),
    (2.0 / 3.0, 0.8),
    (2.0 / 3.0, 0.9),
    (1.0, 0.2),
    (1.0, 0.4),
    (1.0, 0.6),
    (1.0, 0.8),
    (1.0, 0.9),
    (0.5, 0.2),
    (0.5, 0.4),
    (0.5, 0.6),
    (0.5, 0.8),
    (0.5, 0.9),
    (0.25, 0.2),
    (0.25, 0.4),
    (0.25, 0.6),
    (0.25, 0.8),
    (0.25, 0.9),
];

#[test]
fn finite_bearing_matches_an_independent_converged_reynolds_solution() {
    // Reference: `independent_reynolds` on 96, 192, 384 nodes around (rows
    // refined with them), Richardson-extrapolated. The unit (Raimondi-Boyd
    // condition, `inlet_at_max_film`) on 72, 144, 288 nodes, extrapolated the same
    // way. Two consistent second-order discretisations of one continuum
    // problem have one limit: the two extrapolations must agree within the sum
    // of their grid convergence indices, GCI = Fs x bar (Roache 1998, ch. 5),
    // with the conservative factor of safety Fs = 3 (the attitude's convergence
    // is not checked to be monotone, and at eps = 0.9 the grids are not fully in
    // the asymptotic range). The unit's default grid (72 around) must be within
    // 1 % of the reference in load (the grid claim of the physics docs).
    // The same for the default, fully periodic film (no feed line), against the
    // reference solved without the feed line.
    let omega = 100.0;
    for (feed, (ld, eps)) in [true, false].into_iter().flat_map(|f| DESIGN_POINTS.map(|d| (f, d))) {
        let base_m = ((ld * 96.0 / (2.0 * PI)).round() as usize).max(4);
        let r = [1usize, 2, 4].map(|k| independent_reynolds(ld, eps, 96 * k, base_m * k, feed));
        let (w_ref, w_bar, w_order) = richardson(r.map(|x| x.0));
        let (a_ref, a_bar, _) = richardson(r.map(|x| x.1));
        let base_nz = with_ld(ld, 72).n_z;
        let u = [1usize, 2, 4].map(|k| {
            let mut p = with_ld(ld, 72 * k);
            p.n_z = base_nz * k;
            p.inlet_at_max_film = feed;
            // solved tightly: the comparison is of discretisations, not of solver stops
            p.tolerance = 1e-11;
            let (w, att, _) = steady(&p, eps);
            // dimensionless as the reference: W / (eta omega R^4 / c^2)
            (w / (p.viscosity * omega * p.radius.powi(4) / (p.clearance * p.clearance)), att)
        });
        let (w_unit, w_unit_bar, u_order) = richardson(u.map(|x| x.0));
        let (a_unit, a_unit_bar, _) = richardson(u.map(|x| x.1));
        eprintln!(
            "feed {feed} L/D {ld} eps {eps}: reference W {w_ref:.6} +- {w_bar:.1e} (order {w_order:.2}), phi {:.3} deg +- {:.1e}; unit limit W {w_unit:.6} +- {w_unit_bar:.1e} (order {u_order:.2}), phi {:.3} deg +- {:.1e}; default grid W {:.6} ({:+.3} %), phi {:.3} deg",
            a_ref.to_degrees(),
            a_bar.to_degrees(),
            a_unit.to_degrees(),
            a_unit_bar.to_degrees(),
            u[0].0,
            100.0 * (u[0].0 / w_ref - 1.0),
            u[0].1.to_degrees()
        );
        // (floors: 1e-6 of the load and 1e-5 rad of attitude, where the bars of the
        // fast-converging low-eccentricity cases fall below what the free cavitation
        // boundary's lower-order error terms leave; 1e-5 rad = 6e-4 deg, far below any
        // chart or table)
        const FS: f64 = 3.0;
        assert!((w_unit - w_ref).abs() <= FS * (w_bar + w_unit_bar) + 1e-6 * w_ref, "feed {feed} L/D {ld} eps {eps}: load limits {w_unit} vs {w_ref} (bars {w_unit_bar:e}, {w_bar:e})");
        assert!((a_unit - a_ref).abs() <= FS * (a_bar + a_unit_bar) + 1e-5, "feed {feed} L/D {ld} eps {eps}: attitude limits {a_unit} vs {a_ref} (bars {a_unit_bar:e}, {a_bar:e})");
        // the default grid's error is what the unit's own Richardson estimate says
        // (GCI, Fs = 1.25: three grids with the observed order near 2), and at the E6
        // length (72 x 16) below 1 %, the claim of the physics docs
        let err72 = (u[0].0 - w_ref).abs();
        assert!(err72 <= 1.25 * (u[0].0 - w_unit).abs() + FS * (w_bar + w_unit_bar), "feed {feed} L/D {ld} eps {eps}: default grid {} vs {w_ref}", u[0].0);
        if (ld - 2.0 / 3.0).abs() < 1e-12 {
            assert!(err72 < 0.01 * w_ref, "feed {feed} L/D {ld} eps {eps}: default grid load error {}", err72 / w_ref);
        }
    }
}

/// Readings of the Raimondi-Boyd charts (two to three digits) for worked cases,
/// from "Mechanical Engineering Design - Journal Bearings, validation",
/// http://mechengdesign.co.uk/PlannedWeb/JournalBearing/validationbearing.htm
/// (columns "Chart results": d 100 mm, L 100 mm: eps 0.47, S 0.2, phi 58.5 deg;
/// d 40 mm, L 40 mm: eps 0.59, S 0.132, phi 52 deg; d 20 mm, L 5 mm: eps 0.925,
/// S 0.04, phi 17 deg). Columns: L/D, eps, S, phi [deg].
const RAIMONDI_BOYD_CHART_READINGS: [(f64, f64, f64, f64); 3] = [(1.0, 0.47, 0.2, 58.5), (1.0, 0.59, 0.132, 52.0), (0.25, 0.925, 0.04, 17.0)];

#[test]
fn raimondi_boyd_chart_readings() {
    // In those worked cases S follows from the data and eps, phi were read off the
    // charts at that S: so find the model's eps at the same S (bisection, S falls
    // with eps) and compare eps to 0.015 and phi to 1.5 deg (chart-reading accuracy:
    // the L/D = 1 curve at S = 0.132 is read to about one minor division, 0.01).
    for (ld, eps_read, s, phi) in RAIMONDI_BOYD_CHART_READINGS {
        let mut p = with_ld(ld, 72);
        p.inlet_at_max_film = true;
        let (mut lo, mut hi) = (eps_read - 0.03, eps_read + 0.03);
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if steady(&p, mid).2.sommerfeld > s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let eps = 0.5 * (lo + hi);
        let (_, att, _) = steady(&p, eps);
        assert!((eps - eps_read).abs() < 0.015, "L/D {ld} S {s}: eps {eps} vs {eps_read}");
        assert!((att.to_degrees() - phi).abs() < 1.5, "L/D {ld} S {s}: phi {} vs {phi}", att.to_degrees());
    }
}

#[test]
fn warm_start_gives_the_same_answer_in_fewer_sweeps() {
    // Warm start changes only the initial guess of PSOR: the converged field
    // is the same to the solver tolerance, reached in fewer sweeps. States of
    // two consecutive macro steps of 1e-5 s of a journal moving at 1 mm/s.
    let p = film_only();
    let c = p.clearance;
    let (vx, vy) = (0.6e-3, -0.8e-3);
    let s0 = (0.1 * c, -0.5 * c, vx, vy, 180.0);
    let dt = 1e-5;
    let s1 = (s0.0 + vx * dt, s0.1 + vy * dt, vx * 1.001, vy * 1.001, 180.0);
    let mut field = Field::default();
    let (_, st0) = evaluate(&p, &mut field, s0.0, s0.1, s0.2, s0.3, s0.4);
    let (warm, sw) = evaluate(&p, &mut field, s1.0, s1.1, s1.2, s1.3, s1.4);
    let (cold, sc) = evaluate(&p, &mut Field::default(), s1.0, s1.1, s1.2, s1.3, s1.4);
    assert!(sw.converged && sc.converged && st0.converged);
    assert!(sw.sweeps as f64 * 1.5 < sc.sweeps as f64, "warm {} vs cold {} sweeps", sw.sweeps, sc.sweeps);
    let f = cold.fx.hypot(cold.fy);
    let tol = 100.0 * p.tolerance;
    assert!((warm.fx - cold.fx).abs() < tol * f && (warm.fy - cold.fy).abs() < tol * f);
}

#[test]
fn predicted_active_set_gives_the_cold_answer_in_fewer_solves() {
    // The active-set warm start extrapolates the last two signed solutions:
    // along an engine-like orbit (steps of 1e-5 s) every solve is bit for bit
    // the cold solve (the discrete complementarity solution is unique), and it
    // takes fewer linear solves than warm-starting from the last cavitated set
    // alone (the prediction dropped before every solve).
    let p = FdParams::default();
    let c = p.clearance;
    let w = 2.0 * std::f64::consts::PI * 30.0;
    let state = |k: usize| {
        let t = k as f64 * 1e-5;
        let (e, e_dot) = (c * (0.35 + 0.25 * (w * t).sin()), c * 0.25 * w * (w * t).cos());
        let psi = -std::f64::consts::FRAC_PI_2 + 0.8 * (0.5 * w * t).sin();
        let psi_dot = 0.4 * w * (0.5 * w * t).cos();
        let (sp, cp) = psi.sin_cos();
        (e * cp, e * sp, e_dot * cp - e * psi_dot * sp, e_dot * sp + e * psi_dot * cp)
    };
    let (mut predicted, mut last_set) = (Field::default(), Field::default());
    let (mut n_pred, mut n_last) = (0, 0);
    for k in 0..300 {
        let (x, y, vx, vy) = state(k);
        let (o, sp) = evaluate(&p, &mut predicted, x, y, vx, vy, 188.5);
        last_set.signed = Default::default();
        let (o_last, sl) = evaluate(&p, &mut last_set, x, y, vx, vy, 188.5);
        let cold = evaluate_cold(&p, x, y, vx, vy, 188.5);
        assert!(sp.converged && sl.converged);
        assert_eq!((o.fx.to_bits(), o.fy.to_bits(), o.torque.to_bits()), (cold.fx.to_bits(), cold.fy.to_bits(), cold.torque.to_bits()), "step {k}");
        assert_eq!((o_last.fx.to_bits(), o_last.fy.to_bits()), (cold.fx.to_bits(), cold.fy.to_bits()), "step {k}");
        if k > 0 {
            n_pred += sp.sweeps;
            n_last += sl.sweeps;
        }
    }
    // (measured: 299 solves for 299 steps, one each, against 324)
    assert!(n_pred < n_last && n_pred <= 305, "predicted {n_pred} vs last set {n_last} solves");
}

#[test]
fn active_set_and_psor_agree() {
    // Two independent solvers of the same discrete complementarity problem:
    // the active-set direct solution and PSOR to a tight tolerance.
    let c = film_only().clearance;
    for (x, y, vx, vy, omega) in [(0.0, -0.6 * c, 0.0, 0.0, 100.0), (0.3 * c, -0.4 * c, 2e-3, -1e-3, 188.5), (0.5 * c, 0.0, -3e-3, 0.0, 0.0)] {
        let mut p = film_only();
        let direct = evaluate_cold(&p, x, y, vx, vy, omega);
        p.use_psor = true;
        p.tolerance = 1e-12;
        let iter = evaluate_cold(&p, x, y, vx, vy, omega);
        let f = direct.fx.hypot(direct.fy);
        assert!((direct.fx - iter.fx).abs() < 1e-8 * f && (direct.fy - iter.fy).abs() < 1e-8 * f, "{direct:?} vs {iter:?}");
    }
}

#[test]
fn rotating_the_state_rotates_the_force() {
    // Isotropic bushing: rotating position and velocity by beta rotates the force.
    let p = film_only();
    let c = p.clearance;
    let (x, y, vx, vy, omega) = (0.4 * c, -0.3 * c, 20.0 * c, 35.0 * c, 188.5);
    let o = evaluate_cold(&p, x, y, vx, vy, omega);
    for beta in [0.3, 1.7, -2.2] {
        let (s, co) = f64::sin_cos(beta);
        let rot = |a: f64, b: f64| (co * a - s * b, s * a + co * b);
        let (xr, yr) = rot(x, y);
        let (vxr, vyr) = rot(vx, vy);
        let or = evaluate_cold(&p, xr, yr, vxr, vyr, omega);
        let (fxe, fye) = rot(o.fx, o.fy);
        let f = o.fx.hypot(o.fy);
        assert!((or.fx - fxe).abs() < 1e-6 * f && (or.fy - fye).abs() < 1e-6 * f);
        assert!(rel(or.torque, o.torque) < 1e-6);
    }
}

#[test]
fn film_never_does_positive_work_in_pure_squeeze() {
    // Energy: with omega = 0, F . v = int p dh/dt dA = -(1/12 eta) int h^3 |grad p|^2 dA <= 0
    // (multiply Reynolds by p, integrate by parts; p = 0 on the edges and the cavitation boundary).
    let p = film_only();
    let c = p.clearance;
    let mut state = 987654321u64;
    let mut rnd = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..40 {
        let eps = 0.9 * rnd();
        let psi = 2.0 * PI * rnd();
        let vx = c * 1000.0 * (rnd() - 0.5);
        let vy = c * 1000.0 * (rnd() - 0.5);
        let o = evaluate_cold(&p, eps * c * psi.cos(), eps * c * psi.sin(), vx, vy, 0.0);
        let power = o.fx * vx + o.fy * vy;
        assert!(power < 0.0, "positive work {power} at eps {eps}");
    }
}

#[test]
fn poiseuille_torque_equals_direct_shear_quadrature() {
    // The Poiseuille part of the journal torque, -R^2 int (h / 2R) dp/dtheta dtheta dz,
    // evaluated directly on the solved field with central differences, must
    // equal the by-parts form -(e/2) F_t used by the physics (to discretisation
    // accuracy); the Couette part is Petroff with its multiplier (thesis eq. 4.15).
    let p = film_only();
    let (c, r, l, eta) = (p.clearance, p.radius, p.length, p.viscosity);
    let (eps, omega) = (0.6, 150.0);
    let mut field = Field::default();
    let (o, _) = evaluate(&p, &mut field, 0.0, -eps * c, 0.0, 0.0, omega);
    let (nt, m) = (p.n_theta, p.rows());
    let dt = 2.0 * PI / nt as f64;
    let dz = l / p.n_z as f64;
    let s = omega * eps; // hypot(A, B) for the steady case
    let mut sum = 0.0;
    for i in 0..nt {
        let ip = (i + 1) % nt;
        let im = (i + nt - 1) % nt;
        let h = c * (1.0 + eps * (i as f64 * dt).cos());
        for j in 0..m {
            let dpdt = eta * r * r * s / (c * c) * (field.p[ip * m + j] - field.p[im * m + j]) / (2.0 * dt);
            let wz = if j == 0 { 0.5 } else { 1.0 };
            sum += wz * h / (2.0 * r) * dpdt * dt * dz;
        }
    }
    let t_pois_direct = -r * r * 2.0 * sum;
    let t_couette = -2.0 * PI * eta * omega * r.powi(3) * l / (c * (1.0 - eps * eps).sqrt());
    let t_pois = o.torque - t_couette;
    assert!(rel(t_pois, t_pois_direct) < 0.01, "{t_pois} vs {t_pois_direct}");
    assert!(o.torque < 0.0 && t_pois < 0.0, "friction opposes omega > 0");
}

#[test]
fn contact_near_and_beyond_eps_one_is_finite_and_the_greenwood_tripp_load() {
    let p = FdParams::default();
    let c = p.clearance;
    let mut field = Field::default();
    let mut last = 0.0;
    for k in 0..=30 {
        let eps = 0.9 + 0.01 * k as f64; // 0.9 .. 1.2
        let (o, _) = evaluate(&p, &mut field, 0.0, -eps * c, 0.0, 0.0, 188.5);
        for v in [o.fx, o.fy, o.torque, o.h_min, o.attitude_angle, o.friction_coefficient, o.power_loss, o.sommerfeld, o.asperity_load] {
            assert!(v.is_finite(), "eps {eps}: non-finite output");
        }
        if c * (1.0 - eps) < p.roughness.sigma {
            assert!(o.asperity_load > 0.0);
        }
        assert!(o.asperity_load >= last);
        last = o.asperity_load;
        // and it is the Greenwood-Tripp load, evaluated here independently of
        // tribology: nominal pressure p_a = (8 sqrt2 / 15) pi (zeta beta sigma)^2
        // sqrt(sigma / beta) E* F_5/2(h / sigma) (Greenwood and Tripp 1970; thesis
        // eq. 4.44), F_5/2 by its defining integral, the radial force
        // R L int p_a(c (1 + eps cos theta)) cos theta dtheta by composite Simpson on
        // 20,000 intervals (both quadratures converged far below 1e-9; the unit's
        // 64-point Gauss-Legendre rule on the contact arc is exact to about 1e-12
        // for this smooth integrand): equal to 1e-7.
        let g = &p.roughness;
        let k = 8.0 * 2f64.sqrt() / 15.0 * PI * g.zeta_beta_sigma.powi(2) * g.sigma_over_beta.sqrt() * g.e_star;
        let n = 20_000;
        let dt = 2.0 * PI / n as f64;
        let mut fr = 0.0;
        for i in 0..=n {
            let t = i as f64 * dt;
            let w = if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
            fr += w * k * f_5_2_by_quadrature(c * (1.0 + eps * t.cos()) / g.sigma) * t.cos();
        }
        let expected = (p.radius * p.length * fr * dt / 3.0).abs();
        assert!((o.asperity_load - expected).abs() <= 1e-7 * expected + 1e-9 * k * p.radius * p.length, "eps {eps}: unit {} vs Greenwood-Tripp {expected}", o.asperity_load);
    }
}

/// `F_5/2(lambda) = (2 pi)^-1/2 int_lambda^inf (s - lambda)^5/2 exp(-s^2 / 2) ds`
/// (Greenwood and Tripp 1970, Gaussian asperity heights), with `s = lambda + u^2`:
/// `(2 / sqrt(2 pi)) int_0^inf u^6 exp(-(lambda + u^2)^2 / 2) du`, composite Simpson
/// on 4,000 intervals up to where the exponent is below e^-72.
fn f_5_2_by_quadrature(lambda: f64) -> f64 {
    if lambda > 12.0 {
        return 0.0;
    }
    let u_max = (12.0 - lambda).sqrt();
    let n = 4000;
    let du = u_max / n as f64;
    let f = |u: f64| u.powi(6) * (-(lambda + u * u).powi(2) / 2.0).exp();
    let mut sum = f(0.0) + f(u_max);
    for i in 1..n {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * du);
    }
    2.0 / (2.0 * PI).sqrt() * sum * du / 3.0
}

// ----- unit shell -----

fn store() -> Store {
    Store::from_spec(&JournalBearingFdUnit::spec())
}

#[test]
fn spec_is_valid_and_matches_the_short_bearing_interface() {
    let spec = JournalBearingFdUnit::spec();
    fmu_export::testing::check_spec(&spec).unwrap();
    for name in ["x", "y", "vx", "vy", "omega", "oil_temperature", "radius", "length", "clearance", "viscosity", "use_vogel", "n_theta", "n_z", "fx", "fy", "torque", "eccentricity_ratio", "h_min", "attitude_angle", "friction_coefficient", "power_loss", "sommerfeld", "asperity_load"] {
        assert!(spec.find(name).is_some(), "{name} missing");
    }
    assert!(spec.capabilities.provides_directional_derivative);
}

#[test]
fn non_physical_parameters_are_refused() {
    for (vr, v) in [(CLEARANCE, 0.0), (LENGTH, -0.01), (VISCOSITY, 0.0), (TOLERANCE, 0.0), (SOR_OMEGA, 2.5)] {
        let mut s = store();
        s.set_real(vr, v);
        assert!(matches!(JournalBearingFdUnit::new(&s, &mut Ctx::new("t")), Err(UnitError::Parameter { .. })), "{v} accepted");
    }
    for (vr, v) in [(N_Z, 15), (N_Z, 0), (N_THETA, 4), (N_THETA, -3), (MAX_SWEEPS, 0)] {
        let mut s = store();
        s.set_integer(vr, v);
        assert!(matches!(JournalBearingFdUnit::new(&s, &mut Ctx::new("t")), Err(UnitError::Parameter { .. })), "{v} accepted");
    }
    assert!(JournalBearingFdUnit::new(&store(), &mut Ctx::new("t")).is_ok());
}

#[test]
fn state_rollback_is_exact() {
    // FMU state = postcard of the unit (with its warm-start field): restoring
    // it and repeating a step gives bit-identical outputs.
    let mut s = store();
    let mut ctx = Ctx::new("t");
    s.set_real(OMEGA, 188.5);
    s.set_real(Y, -15e-6);
    // do_step defers the solve to the output read (CompletedOutputsPending):
    // compute_outputs is what the FMI shell then calls.
    let mut u = JournalBearingFdUnit::new(&s, &mut ctx).unwrap();
    assert_eq!(u.do_step(0.0, 1e-4, &mut s, &mut ctx).unwrap(), StepOutcome::CompletedOutputsPending);
    u.compute_outputs(1e-4, &mut s, &mut ctx).unwrap();
    let saved = postcard::to_allocvec(&u).unwrap();
    s.set_real(X, 3e-6);
    u.do_step(1e-4, 1e-4, &mut s, &mut ctx).unwrap();
    u.compute_outputs(2e-4, &mut s, &mut ctx).unwrap();
    let first = (s.real(FX), s.real(FY), s.real(TORQUE), s.real(SOLVER_SWEEPS));
    let mut back: JournalBearingFdUnit = postcard::from_bytes(&saved).unwrap();
    back.do_step(1e-4, 1e-4, &mut s, &mut ctx).unwrap();
    back.compute_outputs(2e-4, &mut s, &mut ctx).unwrap();
    let second = (s.real(FX), s.real(FY), s.real(TORQUE), s.real(SOLVER_SWEEPS));
    assert_eq!(first, second);
    // and the outputs equal the physics called directly (cold start, same tolerance)
    let o = evaluate_cold(&film_or_default(), 3e-6, -15e-6, 0.0, 0.0, 188.5);
    assert!(rel(first.0, o.fx) < 1e-5 && rel(first.1, o.fy) < 1e-5);
}

fn film_or_default() -> FdParams {
    FdParams::default()
}

#[test]
fn vogel_switch_scales_the_force() {
    let mut s = store();
    let mut ctx = Ctx::new("t");
    s.set_real(OMEGA, 188.5);
    s.set_real(Y, -12e-6);
    let mut u = JournalBearingFdUnit::new(&s, &mut ctx).unwrap();
    u.compute_outputs(0.0, &mut s, &mut ctx).unwrap();
    let f_iso = s.real(FY);
    s.set_boolean(USE_VOGEL, true);
    s.set_real(OIL_TEMPERATURE, 373.15);
    let mut u = JournalBearingFdUnit::new(&s, &mut ctx).unwrap();
    u.compute_outputs(0.0, &mut s, &mut ctx).unwrap();
    // docs/model.md section 2 Vogel law at 100 C: 9.717 mPa s; the film force is linear in eta.
    assert!(rel(s.real(VISCOSITY_USED), 9.717e-3) < 1e-3);
    assert!(rel(s.real(FY), f_iso * s.real(VISCOSITY_USED) / 0.018) < 1e-6);
}

#[test]
fn directional_derivatives_match_central_differences() {
    // Against plain central differences of cold, tightly converged solves with a
    // 10x larger step (independent of the unit's step choice and warm start).
    let mut s = store();
    let mut ctx = Ctx::new("t");
    let (x, y, vx, vy, omega) = (6e-6, -14e-6, 2e-3, -1e-3, 188.5);
    for (vr, v) in [(X, x), (Y, y), (VX, vx), (VY, vy), (OMEGA, omega)] {
        s.set_real(vr, v);
    }
    let mut u = JournalBearingFdUnit::new(&s, &mut ctx).unwrap();
    u.compute_outputs(0.0, &mut s, &mut ctx).unwrap();
    let p = FdParams { tolerance: 1e-12, ..FdParams::default() };
    for (k, h) in [(X, 1e-8), (VY, 1e-5)] {
        let mut out = [0.0; 2];
        u.directional_derivative(0.0, &mut s, &[FX, FY], &[k], &[1.0], &mut out, &mut ctx).unwrap();
        let mut st = [x, y, vx, vy];
        let idx = if k == X { 0 } else { 3 };
        st[idx] += h;
        let op = evaluate_cold(&p, st[0], st[1], st[2], st[3], omega);
        st[idx] -= 2.0 * h;
        let om = evaluate_cold(&p, st[0], st[1], st[2], st[3], omega);
        let ref_fx = (op.fx - om.fx) / (2.0 * h);
        let ref_fy = (op.fy - om.fy) / (2.0 * h);
        let scale = ref_fx.hypot(ref_fy);
        assert!((out[0] - ref_fx).abs() < 1e-3 * scale && (out[1] - ref_fy).abs() < 1e-3 * scale, "{out:?} vs ({ref_fx}, {ref_fy})");
    }
}

/// Central difference of `(fx, fy)` of cold solves along input `i` of
/// `[x, y, vx, vy, omega]` with step `h`.
fn full_solve_difference(p: &FdParams, u0: [f64; 5], i: usize, h: f64) -> (f64, f64) {
    let (mut up, mut um) = (u0, u0);
    up[i] += h;
    um[i] -= h;
    let op = evaluate_cold(p, up[0], up[1], up[2], up[3], up[4]);
    let om = evaluate_cold(p, um[0], um[1], um[2], um[3], um[4]);
    ((op.fx - om.fx) / (2.0 * h), (op.fy - om.fy) / (2.0 * h))
}

#[test]
fn frozen_set_jacobian_matches_central_differences_of_the_full_solve() {
    // The reference: central differences of the full complementarity solve
    // (cold, every side its own active-set iteration), step 1e-5 of each
    // input's scale (c for positions, c omega for velocities, omega): small
    // enough that no node changes its cavitation set, so the difference is
    // the derivative of the same linear problem to O(h^2) + round-off (about
    // 1e-10 measured, 3.8e-8 at eps 0.95 where the O(h^2) term is largest).
    // E6-like states over eps 0.2 - 0.95, one without rotation.
    let p = FdParams::default();
    let c = p.clearance;
    let scale = [c, c, c * 188.5, c * 188.5, 188.5];
    let states = [
        [6e-6, -14e-6, 2e-3, -1e-3, 188.5],
        [0.1 * c, -0.3 * c, 0.5e-3, 1e-3, 188.5],
        [0.5 * c, -0.7 * c, -1e-3, 2e-3, 188.5],
        [0.0, -0.95 * c, 0.0, 0.0, 188.5],
        [0.3 * c, 0.2 * c, 0.0, -3e-3, 0.0],
    ];
    let mut large_step_worst: f64 = 0.0;
    for u0 in states {
        let j = physics::force_jacobian(&p, &mut Field::default(), u0[0], u0[1], u0[2], u0[3], u0[4]).expect("defined off the centre and in motion");
        // Column size in force per input scale, to compare columns of different units.
        let norm = (0..5).map(|k| j[0][k].hypot(j[1][k]) * scale[k]).fold(0.0, f64::max);
        for i in 0..5 {
            let (dfx, dfy) = full_solve_difference(&p, u0, i, 1e-5 * scale[i]);
            let err = (dfx - j[0][i]).hypot(dfy - j[1][i]) * scale[i] / norm;
            assert!(err < 1e-7, "state {u0:?}, input {i}: J ({}, {}) vs differences ({dfx}, {dfy}): {err:e}", j[0][i], j[1][i]);
            let (dfx, dfy) = full_solve_difference(&p, u0, i, 1e-3 * scale[i]);
            large_step_worst = large_step_worst.max((dfx - j[0][i]).hypot(dfy - j[1][i]) * scale[i] / norm);
        }
    }
    // Steps of 1e-3 of the scale move nodes across the cavitation boundary:
    // there the secant of the full solve and the frozen-set derivative part
    // (5.5e-3 of the column size measured, at eps 0.3), never by much.
    assert!(large_step_worst > 1e-4 && large_step_worst < 2e-2, "{large_step_worst:e}");
}

#[test]
fn jacobian_after_a_state_restore_is_bit_identical() {
    // The factor is not serialised: after a restore it is rebuilt from the
    // kept cavitated set, so the directional derivatives repeat bit for bit.
    let mut s = store();
    let mut ctx = Ctx::new("t");
    for (vr, v) in [(X, 6e-6), (Y, -14e-6), (VX, 2e-3), (VY, -1e-3), (OMEGA, 188.5)] {
        s.set_real(vr, v);
    }
    let mut u = JournalBearingFdUnit::new(&s, &mut ctx).unwrap();
    u.compute_outputs(0.0, &mut s, &mut ctx).unwrap();
    let saved = postcard::to_allocvec(&u).unwrap();
    let columns = |u: &mut JournalBearingFdUnit, s: &mut Store, ctx: &mut Ctx| {
        [X, Y, VX, VY].map(|k| {
            let mut out = [0.0; 2];
            u.directional_derivative(0.0, s, &[FX, FY], &[k], &[1.0], &mut out, ctx).unwrap();
            out
        })
    };
    let first = columns(&mut u, &mut s, &mut ctx);
    let mut back: JournalBearingFdUnit = postcard::from_bytes(&saved).unwrap();
    assert_eq!(first, columns(&mut back, &mut s, &mut ctx));
    // and they are the physics' Jacobian
    let j = physics::force_jacobian(&FdParams::default(), &mut Field::default(), 6e-6, -14e-6, 2e-3, -1e-3, 188.5).unwrap();
    for k in 0..4 {
        assert_eq!(first[k], [j[0][k], j[1][k]]);
    }
}
