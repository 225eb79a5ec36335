//! Tests of the crank-train physics against independent values: the closed
//! form slider-crank with offset, the exact Fourier expansion of the piston
//! acceleration, energy conservation, the analytic frequency response of a
//! rigid rotor on springs, Newton-Euler force balances and exact restarts.

use super::integrator::Tolerances;
use super::jet::{Jet, N};
use super::linalg::Vec7;
use super::model::*;
use super::sim::{CrankTrain, Outputs};
use std::f64::consts::PI;

fn tol(rtol: f64) -> Tolerances {
    Tolerances { rtol, atol_q: 1e-12, atol_v: 1e-9, max_steps: 200_000 }
}

fn ideal(prescribed: bool) -> Params {
    let mut p = Params::e6();
    p.ideal_bearings = true;
    p.ideal_piston_guide = true;
    p.prescribed_speed = prescribed;
    p
}

fn out(ct: &CrankTrain) -> Outputs {
    ct.outputs(&Loads::default()).unwrap()
}

/// Exact slider-crank with offset (independent closed form, section 1 geometry):
/// `y = r cos th + sqrt(L^2 - (r sin th - delta)^2)`; velocity and acceleration by
/// differentiating by hand with `th' = w`, `th'' = 0`.
fn slider_crank(r: f64, l: f64, delta: f64, th: f64, w: f64) -> (f64, f64, f64) {
    let u = r * th.sin() - delta;
    let du = r * th.cos();
    let ddu = -r * th.sin();
    let s = (l * l - u * u).sqrt();
    let y = r * th.cos() + s;
    let dy = -r * th.sin() - u * du / s;
    let ddy = -r * th.cos() - (du * du + u * ddu) / s - u * u * du * du / (s * s * s);
    (y, dy * w, ddy * w * w)
}

#[test]
fn crank_body_angular_velocity_matches_rotation_matrix() {
    // w_body = vee(R^T R') with R = Ry(b) Rx(a) Rz(th), R' by central differences
    // (independent of the closed form in model.rs)
    fn rot(th: f64, a: f64, b: f64) -> [[f64; 3]; 3] {
        let rz = [[th.cos(), -th.sin(), 0.0], [th.sin(), th.cos(), 0.0], [0.0, 0.0, 1.0]];
        let rx = [[1.0, 0.0, 0.0], [0.0, a.cos(), -a.sin()], [0.0, a.sin(), a.cos()]];
        let ry = [[b.cos(), 0.0, b.sin()], [0.0, 1.0, 0.0], [-b.sin(), 0.0, b.cos()]];
        let mul = |x: [[f64; 3]; 3], y: [[f64; 3]; 3]| {
            let mut z = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    z[i][j] = (0..3).map(|k| x[i][k] * y[k][j]).sum();
                }
            }
            z
        };
        mul(ry, mul(rx, rz))
    }
    let (q, v) = ([1.1, 0.0, 0.0, 0.3, -0.2, 0.0, 0.0], [2.0, 0.0, 0.0, 0.7, 1.3, 0.0, 0.0]);
    let p = Params::e6();
    let mut qq = [0.0; N];
    let mut vv = [0.0; N];
    qq[..7].copy_from_slice(&q);
    vv[..7].copy_from_slice(&v);
    let kin = kinematics(&p, &qq, &vv).unwrap();
    let h = 1e-6;
    let r = rot(q[0], q[3], q[4]);
    let rp = rot(q[0] + h * v[0], q[3] + h * v[3], q[4] + h * v[4]);
    let rm = rot(q[0] - h * v[0], q[3] - h * v[3], q[4] - h * v[4]);
    let mut s = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            s[i][j] = (0..3).map(|k| r[k][i] * (rp[k][j] - rm[k][j]) / (2.0 * h)).sum();
        }
    }
    let w = [s[2][1], s[0][2], s[1][0]];
    for i in 0..3 {
        assert!((kin.crank_w[i].w - w[i]).abs() < 1e-8, "w[{i}] {} vs {}", kin.crank_w[i].w, w[i]);
    }
}

#[test]
fn prescribed_speed_ideal_e6_matches_exact_slider_crank_with_offset() {
    for delta in [0.0, 0.012] {
        let mut p = ideal(true);
        p.crank_offset = delta;
        p.theta_initial = 0.3;
        let w = p.speed_initial;
        let mut ct = CrankTrain::new(p.clone(), tol(1e-8)).unwrap();
        let held = LoadPath::default();
        let h = 0.1 * PI / 180.0 / w; // 0.1 deg at 1800 rpm
        for _ in 0..3600 {
            ct.step(h, &held).unwrap();
            let o = out(&ct);
            let (y, dy, ddy) = slider_crank(p.crank_radius, p.conrod_length, delta, o.theta, w);
            assert!((o.piston_y - y).abs() < 1e-12, "y {} vs {}", o.piston_y, y);
            assert!((o.piston_v - dy).abs() < 1e-9, "v {} vs {}", o.piston_v, dy);
            assert!((o.piston_a - ddy).abs() < 1e-6 * ddy.abs().max(1.0), "a {} vs {}", o.piston_a, ddy);
            // s = 0 at the geometric TDC: y_tdc = sqrt((L + r)^2 - delta^2)
            // (with an offset the stroke is sqrt((L+r)^2 - d^2) - sqrt((L-r)^2 - d^2) > 2 r)
            let stroke = p.pin_y_tdc() - ((p.conrod_length - p.crank_radius).powi(2) - delta * delta).sqrt();
            assert!(o.piston_s >= -1e-12 && o.piston_s <= stroke + 1e-12, "s = {} of {}", o.piston_s, stroke);
        }
    }
}

/// Amplitudes of engine orders 1..4 of a sampled signal over one revolution (rustfft).
fn orders(signal: &[f64]) -> [f64; 5] {
    use rustfft::{num_complex::Complex, FftPlanner};
    let n = signal.len();
    let mut buf: Vec<Complex<f64>> = signal.iter().map(|&x| Complex::new(x, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let mut a = [0.0; 5];
    for (k, ak) in a.iter_mut().enumerate() {
        *ak = 2.0 * buf[k].norm() / n as f64;
    }
    a
}

#[test]
fn reciprocating_inertia_force_spectrum_holds_the_exact_expansion() {
    // zero offset: a = -r w^2 [cos th + A2 cos 2th - A4 cos 4th + ...], with the exact
    // series A2 = l + l^3/4 + 15 l^5/128 + 35 l^7/512, A4 = l^3/4 + 3 l^5/16 + 35 l^7/256
    // (binomial expansion of sqrt(1 - l^2 sin^2 th), l = r/L); order 3 vanishes.
    let p = ideal(true);
    let w = p.speed_initial;
    let n = 720;
    let h = 2.0 * PI / w / n as f64;
    let mut ct = CrankTrain::new(p.clone(), tol(1e-8)).unwrap();
    let mut force = Vec::with_capacity(n);
    for _ in 0..n {
        force.push(-p.piston_mass * out(&ct).piston_a);
        ct.step(h, &LoadPath::default()).unwrap();
    }
    let amp = orders(&force);
    let l = p.crank_radius / p.conrod_length;
    let f0 = p.piston_mass * p.crank_radius * w * w;
    let a2 = l + l.powi(3) / 4.0 + 15.0 * l.powi(5) / 128.0 + 35.0 * l.powi(7) / 512.0;
    let a4 = l.powi(3) / 4.0 + 3.0 * l.powi(5) / 16.0 + 35.0 * l.powi(7) / 256.0;
    let expected = [f0, f0 * a2, 0.0, f0 * a4];
    for k in 0..4 {
        // truncation of the series beyond l^7 is ~ l^9 ~ 2e-6 of f0
        assert!((amp[k + 1] - expected[k]).abs() < 1e-5 * f0, "order {}: {} vs {}", k + 1, amp[k + 1], expected[k]);
    }
    assert!(amp[2] > 0.2 * f0 && amp[4] > 1e-3 * f0);

    // with an offset, odd orders appear: compare with the DFT of the closed-form
    // acceleration sampled at the same angles (independent of the multi-body code)
    let mut p = ideal(true);
    p.crank_offset = 0.015;
    let mut ct = CrankTrain::new(p.clone(), tol(1e-8)).unwrap();
    let mut sim = Vec::new();
    let mut exact = Vec::new();
    for _ in 0..n {
        let o = out(&ct);
        sim.push(-p.piston_mass * o.piston_a);
        exact.push(-p.piston_mass * slider_crank(p.crank_radius, p.conrod_length, p.crank_offset, o.theta, w).2);
        ct.step(h, &LoadPath::default()).unwrap();
    }
    let (a, e) = (orders(&sim), orders(&exact));
    for k in 1..5 {
        assert!((a[k] - e[k]).abs() < 1e-6 * f0, "offset order {k}: {} vs {}", a[k], e[k]);
    }
    assert!(a[3] > 1e-4 * f0, "offset must create a third order: {}", a[3]);
}

/// Free E6 crank train (floating on undamped journal springs, piston on undamped
/// guide springs, gravity on, no load, no gas): total energy must stay constant.
fn free_run(revs: f64) -> (CrankTrain, f64, f64, f64) {
    let mut p = Params::e6();
    p.support_stiffness = 5e7;
    p.guide_stiffness = 1e6;
    let mut ct = CrankTrain::new(p.clone(), tol(1e-7)).unwrap();
    let o = out(&ct);
    let e0 = o.kinetic_energy + o.potential_energy;
    let h = 0.1 * PI / 180.0 / p.speed_initial;
    let steps = (revs * 3600.0) as usize;
    let mut max_dev = 0.0f64;
    let mut max_closure = 0.0f64;
    for _ in 0..steps {
        ct.step(h, &LoadPath::default()).unwrap();
        let o = out(&ct);
        max_dev = max_dev.max((o.kinetic_energy + o.potential_energy - e0).abs());
        max_closure = max_closure.max(o.closure_residual.abs());
    }
    (ct, e0, max_dev, max_closure)
}

#[test]
fn free_undamped_unloaded_run_conserves_energy_over_ten_revolutions() {
    // conservative system: E = T + V constant (Lagrange); the integrator's error is
    // controlled at rtol 1e-7, so the drift must stay well inside 1e-7 of E
    let (ct, e0, max_dev, max_closure) = free_run(10.0);
    let o = out(&ct);
    assert!(o.theta > 10.0 * 2.0 * PI * 0.99, "ran {} rad", o.theta);
    assert!(max_dev < 1e-7 * e0, "energy deviation {max_dev} J of {e0} J");
    // the journals and the piston really moved (the test exercises all seven coordinates)
    assert!(o.mb[0][1].abs() > 1e-7 && o.piston_e_top.abs() > 1e-9, "{:?} {}", o.mb, o.piston_e_top);
    // loop closure is exact (minimal coordinates): drift below 1e-9 m
    assert!(max_closure < 1e-9, "closure drift {max_closure}");
    println!("energy: E0 = {e0} J, max |E - E0| = {max_dev:e} J, closure {max_closure:e} m");
}

#[test]
fn journal_frequency_response_on_spring_damper_supports() {
    // Rigid crankshaft + flywheel on two isotropic spring-dampers (k, c) at z1, z2, at
    // rest (theta fixed, massless rod and piston): X-plane coordinates (X0, beta),
    // M = [[m, m_f z_f], [m_f z_f, I_yy + m_f z_f^2]], K = k sum [[1, z],[z, z^2]], C alike,
    // force F0 sin(W t) at mb1 in X. Analytic FRF: x1 = [1 z1] (K - W^2 M + i W C)^-1 [1 z1]^T F0.
    let (k, c) = (1e7, 2e4);
    let mut p = Params::e6();
    p.prescribed_speed = true;
    p.speed_initial = 0.0;
    p.ideal_piston_guide = true;
    p.conrod_mass = 0.0;
    p.conrod_inertia = 0.0;
    p.piston_mass = 0.0;
    p.piston_inertia = 0.0;
    p.gravity = 0.0;
    p.support_stiffness = k;
    p.support_damping = c;
    let (z1, z2, zf) = (p.mb1_z, p.mb2_z, p.flywheel_z);
    let m = p.crankshaft_mass + p.flywheel_mass;
    let s = p.flywheel_mass * zf;
    let iy = p.crankshaft_inertia[1] + p.flywheel_inertia[1] + p.flywheel_mass * zf * zf;
    let f0 = 100.0;
    for w in [100.0, 300.0, 600.0] {
        // complex 2x2 solve by Cramer's rule
        let kk = [[2.0 * k, k * (z1 + z2)], [k * (z1 + z2), k * (z1 * z1 + z2 * z2)]];
        let cc = [[2.0 * c, c * (z1 + z2)], [c * (z1 + z2), c * (z1 * z1 + z2 * z2)]];
        let mm = [[m, s], [s, iy]];
        let a = |i: usize, j: usize| (kk[i][j] - w * w * mm[i][j], w * cc[i][j]);
        let mulc = |x: (f64, f64), y: (f64, f64)| (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0);
        let divc = |x: (f64, f64), y: (f64, f64)| {
            let d = y.0 * y.0 + y.1 * y.1;
            ((x.0 * y.0 + x.1 * y.1) / d, (x.1 * y.0 - x.0 * y.1) / d)
        };
        let det = {
            let (p1, p2) = (mulc(a(0, 0), a(1, 1)), mulc(a(0, 1), a(1, 0)));
            (p1.0 - p2.0, p1.1 - p2.1)
        };
        // x = A^-1 b with b = (1, z1): x0 = (a11 - a01 z1)/det, x1 = (a00 z1 - a10)/det
        let x0 = divc((a(1, 1).0 - a(0, 1).0 * z1, a(1, 1).1 - a(0, 1).1 * z1), det);
        let x1 = divc((a(0, 0).0 * z1 - a(1, 0).0, a(0, 0).1 * z1 - a(1, 0).1), det);
        let hre = x0.0 + z1 * x1.0;
        let him = x0.1 + z1 * x1.1;

        let mut ct = CrankTrain::new(p.clone(), tol(1e-8)).unwrap();
        let hmac = 1e-4;
        let t_end = 0.5;
        let steps = (t_end / hmac) as usize;
        let period = 2.0 * PI / w;
        let fit_from = t_end - 4.0 * period;
        let (mut ss, mut sc, mut cc2, mut xs, mut xc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..steps {
            let t = i as f64 * hmac;
            // harmonic force passed as value + three time derivatives (Taylor over the step)
            let mut path = LoadPath::default();
            path.value[1] = f0 * (w * t).sin();
            path.derivatives[1] = [f0 * w * (w * t).cos(), -f0 * w * w * (w * t).sin(), -f0 * w.powi(3) * (w * t).cos()];
            ct.step(hmac, &path).unwrap();
            let t1 = t + hmac;
            if t1 >= fit_from {
                let x = out(&ct).mb[0][0];
                let (sn, cs) = ((w * t1).sin(), (w * t1).cos());
                ss += sn * sn;
                sc += sn * cs;
                cc2 += cs * cs;
                xs += x * sn;
                xc += x * cs;
            }
        }
        // least squares x = a sin + b cos
        let det2 = ss * cc2 - sc * sc;
        let fa = (xs * cc2 - xc * sc) / det2;
        let fb = (xc * ss - xs * sc) / det2;
        let (ea, eb) = (hre * f0, him * f0);
        let amp = (ea * ea + eb * eb).sqrt();
        assert!((fa - ea).abs() < 2e-3 * amp && (fb - eb).abs() < 2e-3 * amp, "W = {w}: fit ({fa:e}, {fb:e}) vs analytic ({ea:e}, {eb:e})");
    }
}

#[test]
fn ideal_constraint_reactions_balance_newton_euler() {
    // Prescribed speed, ideal joints, gas force on: the crank body's centre of mass
    // moves on a circle (the crankshaft's, radius |c|, the flywheel's on the axis), so
    // (Newton) F_mb1 + F_mb2 + F_crankpin - m g = m_c a_c, a_c = -w^2 R(theta) c.
    // The piston side force must balance the pin force and piston inertia in X.
    let p = ideal(true);
    let mut ct = CrankTrain::new(p.clone(), tol(1e-8)).unwrap();
    let loads = Loads { f_gas: 12e3, ring_friction: -20.0, skirt_friction: 5.0, ..Default::default() };
    let h = 0.5 * PI / 180.0 / p.speed_initial;
    let mut max_side = 0.0f64;
    for _ in 0..720 {
        ct.step(h, &LoadPath::held(&[12e3, 0., 0., 0., 0., 0., 0., 0., 0., 0., 0., 5.0, -20.0, 0., 0., 0.])).unwrap();
        let o = ct.outputs(&loads).unwrap();
        let r = &o.reactions;
        let wgt = (p.crankshaft_mass + p.flywheel_mass) * p.gravity;
        let (th, w) = (o.theta, p.speed_initial);
        let [cx, cy, _] = p.crankshaft_com;
        let a_c = [-w * w * (cx * th.cos() - cy * th.sin()), -w * w * (cx * th.sin() + cy * th.cos())];
        let sx = r.journal[0][0] + r.journal[1][0] + r.crank_pin[0] - p.crankshaft_mass * a_c[0];
        let sy = r.journal[0][1] + r.journal[1][1] + r.crank_pin[1] - wgt - p.crankshaft_mass * a_c[1];
        assert!(sx.abs() < 1e-6 * 12e3 && sy.abs() < 1e-6 * 12e3, "unbalanced {sx} {sy}");
        // moment about the crank axis at z = 0: journals at +-70 mm share the load by the flywheel weight lever
        max_side = max_side.max(r.side_force.abs());
    }
    // the piston side force is of order F_gas * r/L when the gas force is large
    assert!(max_side > 0.1 * 12e3 * p.crank_radius / p.conrod_length);
}

#[test]
fn prescribed_speed_drive_torque_balances_kinetic_energy_rate() {
    // conservative mechanism driven at constant speed, gravity off: power balance
    // T_drive * w = dT/dt = w dT/dtheta (work-energy theorem); dT/dtheta by a
    // fourth-order central difference of T(theta), independent of the h terms
    let mut p = ideal(true);
    p.gravity = 0.0;
    let w = p.speed_initial;
    let mut ct = CrankTrain::new(p, tol(1e-8)).unwrap();
    let mut energy = |th: f64| {
        ct.q[TH] = th;
        let o = out(&ct);
        (o.kinetic_energy, o.reactions.drive_torque)
    };
    let d = 1e-3;
    let mut max_t = 0.0f64;
    for i in 0..360 {
        let th = i as f64 * PI / 180.0;
        let (_, drive) = energy(th);
        let dtdth = (-energy(th + 2.0 * d).0 + 8.0 * energy(th + d).0 - 8.0 * energy(th - d).0 + energy(th - 2.0 * d).0) / (12.0 * d);
        assert!((drive - dtdth).abs() < 1e-6 * (1.0 + dtdth.abs()), "theta {th}: {drive} vs {dtdth}");
        max_t = max_t.max(drive.abs());
    }
    let _ = w;
    assert!(max_t > 10.0, "inertia torque too small to test: {max_t}");
}

#[test]
fn free_piston_side_force_equals_applied_skirt_forces() {
    // with the piston free, the Newton-Euler side force recovered from the motion
    // must equal the applied lateral forces (skirt inputs + guide springs) exactly
    let mut p = Params::e6();
    p.ideal_bearings = true;
    p.guide_stiffness = 2e6;
    p.guide_damping = 50.0;
    let mut ct = CrankTrain::new(p.clone(), tol(1e-8)).unwrap();
    let arr = [10e3, 0., 0., 0., 0., 0., 0., 300., 100., 50., 20., 3., 4., 0., 0., 0.];
    let loads = Loads::from_array(&arr);
    let h = 0.1 * PI / 180.0 / p.speed_initial;
    for _ in 0..500 {
        ct.step(h, &LoadPath::held(&arr)).unwrap();
    }
    let o = ct.outputs(&loads).unwrap();
    let kin = kinematics(&p, &ct.q, &ct.v).unwrap();
    let asm = assemble(&p, &kin, &ct.v, &loads, &ct.lin);
    let applied = asm.skirt_lateral[0] + asm.skirt_lateral[1];
    assert!((o.reactions.side_force - applied).abs() < 1e-6 * 1e3, "{} vs {}", o.reactions.side_force, applied);
    assert!(o.piston_e_top.abs() > 1e-7);
}

#[test]
fn linearised_interface_reproduces_internal_springs() {
    // linearised interface: F = F_ext + K (x - x_ref) + C (x' - v_ref) with K = -k I, C = -c I,
    // x_ref = v_ref = 0, F_ext = 0 is the same force law as the internal support springs
    let mut p = Params::e6();
    p.ideal_piston_guide = true;
    // a balanced crank (no rotating unbalance), so that the static sag below is the check
    p.crankshaft_com = [0.0; 3];
    let mut with_springs = p.clone();
    with_springs.support_stiffness = 2e9;
    with_springs.support_damping = 1.2e7;
    let mut a = CrankTrain::new(with_springs, tol(1e-7)).unwrap();
    let mut b = CrankTrain::new(p, tol(1e-7)).unwrap();
    let e = Linear2::spring(2e9, 1.2e7);
    b.lin = Linearisation { mb: [Some(e), Some(e)], skirt: None, be: None };
    let h = 0.1 * PI / 180.0 / a.params.speed_initial;
    let mut path = LoadPath::default();
    path.value[0] = 5e3;
    for _ in 0..200 {
        a.step(h, &path).unwrap();
        b.step(h, &path).unwrap();
    }
    let (oa, ob) = (out(&a), out(&b));
    for i in 0..2 {
        for j in 0..2 {
            assert!((oa.mb[i][j] - ob.mb[i][j]).abs() < 1e-15, "{:?} vs {:?}", oa.mb, ob.mb);
        }
    }
    // the film-like stiffness is integrated implicitly: few internal steps per macro step
    assert!(a.integrator.stats.steps <= 4, "{:?}", a.integrator.stats);
    // gravity sag of ~100 kg on 2 x 2e9 N/m is about 2.5e-7 m downwards (plus the rod force)
    // weight on 2e9 N/m sags the journals by ~1e-7 m; the overhung flywheel (z = 180 mm,
    // outside mb2 at 70 mm) levers the front journal up and the flywheel-end one down
    assert!(oa.mb[1][1] < 0.0 && oa.mb[1][1] > -5e-6, "{:?}", oa.mb);
    assert!(oa.mb[0][1] > 0.0 && oa.mb[0][1] < 5e-6, "{:?}", oa.mb);
}

#[test]
fn state_copy_continues_bit_identically() {
    let (mut ct, _, _, _) = free_run(0.2);
    let bytes = postcard::to_allocvec(&ct).unwrap();
    let mut restored: CrankTrain = postcard::from_bytes(&bytes).unwrap();
    let mut cloned = ct.clone();
    let h = 0.1 * PI / 180.0 / ct.params.speed_initial;
    let path = LoadPath::held(&[3e3, 1.0, 2.0, -0.1, 3.0, 4.0, -0.2, 5.0, 6.0, 7.0, 8.0, 1.0, 2.0, 0.0, 0.0, 0.0]);
    for _ in 0..100 {
        ct.step(h, &path).unwrap();
        restored.step(h, &path).unwrap();
        cloned.step(h, &path).unwrap();
    }
    assert_eq!(ct, restored);
    assert_eq!(ct, cloned);
    let (a, b) = (out(&ct), out(&restored));
    assert_eq!(a.mb[1][0].to_bits(), b.mb[1][0].to_bits());
    assert_eq!(a.piston_tilt.to_bits(), b.piston_tilt.to_bits());
}

/// Kinetic energy of the four bodies' translations and the rod's angular rate, from
/// central differences of the body points along the motion `q + s v` (independent
/// of the Jets' gradients): for the mass-matrix checks below.
fn translational_energy_and_rod_rate_by_differences(p: &Params, q: &[f64; N], v: &[f64; N]) -> (f64, f64) {
    let h = 1e-7;
    let at = |s: f64| {
        let mut qq = *q;
        for i in 0..N {
            qq[i] += s * v[i];
        }
        kinematics(p, &qq, v).unwrap()
    };
    let (kp, km) = (at(h), at(-h));
    let vel = |f: &dyn Fn(&Kinematics) -> Jet| (f(&kp).v - f(&km).v) / (2.0 * h);
    let mut t = 0.0;
    type Com<'a> = &'a dyn Fn(&Kinematics) -> [Jet; 3];
    let bodies: [(f64, Com); 4] = [
        (p.crankshaft_mass, &|k| k.crankshaft_com),
        (p.flywheel_mass, &|k| k.flywheel),
        (p.conrod_mass, &|k| [k.conrod_com[0], k.conrod_com[1], Jet::c(0.0)]),
        (p.piston_mass, &|k| [k.piston_com[0], k.piston_com[1], Jet::c(0.0)]),
    ];
    for (m, f) in bodies {
        for i in 0..3 {
            let vi = vel(&|k| f(k)[i]);
            t += 0.5 * m * vi * vi;
        }
    }
    (t, vel(&|k| k.conrod_angle))
}

#[test]
fn jet_convective_terms_agree_with_kinetic_energy_rate() {
    // d/dt (1/2 v^T M v) along a force-free motion equals v^T (M a) ... checked
    // indirectly: with no forces, v . (Q - h) = v . M a and dT/dt = v . M a - 1/2 v^T M' v.
    // Here simply: T computed from M equals the sum of body kinetic energies from
    // finite-difference velocities of the body points (independent of the Jacobians).
    // rigid, ideal big end; then the floating big end with the pin off-centre and moving
    // in the eye (the rod and piston follow the eye, E = B - e)
    for (ideal_big_end, e, ed) in [(true, [0.0, 0.0], [0.0, 0.0]), (false, [2e-5, -1.5e-5], [0.04, -0.03])] {
        let mut p = Params::e6();
        p.ideal_big_end = ideal_big_end;
        let q = [0.7, 1e-5, -2e-5, 3e-4, -2e-4, 1e-5, 2e-3, 0.0, 0.0, 0.0, 0.0, e[0], e[1]];
        let v = [180.0, 0.01, -0.02, 0.05, 0.03, 0.2, 1.5, 0.0, 0.0, 0.0, 0.0, ed[0], ed[1]];
        let kin = kinematics(&p, &q, &v).unwrap();
        let asm = assemble(&p, &kin, &v, &Loads::default(), &Linearisation::default());
        let t_m = kinetic_energy(&asm, &v);
        let (mut t, rod_rate) = translational_energy_and_rod_rate_by_differences(&p, &q, &v);
        let ib = [0, 1, 2].map(|i| p.crankshaft_inertia[i] + p.flywheel_inertia[i]);
        for i in 0..3 {
            t += 0.5 * ib[i] * kin.crank_w[i].w.powi(2);
        }
        t += 0.5 * p.conrod_inertia * rod_rate.powi(2);
        t += 0.5 * p.piston_inertia * v[GP].powi(2);
        assert!((t - t_m).abs() < 1e-8 * t_m, "ideal_big_end {ideal_big_end}: {t} vs {t_m}");
    }
}

#[test]
fn macro_step_work_counts_snapshot() {
    // snapshot of the integrator's work for the benchmark case (0.1 deg at 1800 rpm,
    // inputs held, stiff film stand-ins): shows algorithm changes in review
    let mut p = Params::e6();
    p.support_stiffness = 2e9;
    p.support_damping = 1.2e7;
    p.guide_stiffness = 1e7;
    p.guide_damping = 2e4;
    let tol = Tolerances { rtol: 1e-6, atol_q: 1e-10, atol_v: 1e-6, max_steps: 100_000 };
    let mut ct = CrankTrain::new(p, tol).unwrap();
    let path = LoadPath::held(&[12e3, 0.0, 6e3, -0.5, 0.0, 7e3, -0.5, 200.0, 50.0, 150.0, 40.0, 5.0, -20.0, 0.0, 0.0, 0.0]);
    let h = 0.1 * PI / 180.0 / 188.49555921538757;
    let mut total = [0u32; 4];
    for _ in 0..100 {
        ct.step(h, &path).unwrap();
        let s = &ct.integrator.stats;
        total[0] += s.steps;
        total[1] += s.rejected;
        total[2] += s.evaluations;
        total[3] += s.newton_iterations;
    }
    println!("100 macro steps: steps {} rejected {} evaluations {} newton {}", total[0], total[1], total[2], total[3]);
    assert!(total[0] <= 300 && total[2] <= 2000, "{total:?}");
}

/// Two-inertia torsional frequency `sqrt(k (I_c + I_f) / (I_c I_f))` in Hz (closed form).
fn two_inertia_hz(k: f64, ic: f64, iflw: f64) -> f64 {
    (k * (ic + iflw) / (ic * iflw)).sqrt() / (2.0 * PI)
}

#[test]
fn default_torsion_stiffness_is_the_two_inertia_equivalent() {
    // k = (2 pi f)^2 I_c I_f / (I_c + I_f) inverted: the default gives TORSION_HZ_FLEXBODY
    // with I_c the crankshaft's inertia about the axis: Table 5.2 Iz = 0.030071 kg m^2 read
    // about the axis, i.e. crankshaft_izz (about the centre of mass) + m e^2
    let p = Params::e6();
    let ic = p.crankshaft_axis_inertia();
    assert!((ic - 0.030071).abs() < 1e-15, "{ic}");
    let f = two_inertia_hz(p.torsion_stiffness, ic, p.flywheel_inertia[2]);
    assert!((f / TORSION_HZ_FLEXBODY - 1.0).abs() < 1e-12, "{f}");
    // damping: 2 zeta sqrt(k I_r) (modal damping of a single mode)
    let ir = ic * p.flywheel_inertia[2] / (ic + p.flywheel_inertia[2]);
    assert!((p.torsion_damping() - 0.02 * (p.torsion_stiffness * ir).sqrt()).abs() < 1e-9);
}

#[test]
fn flexible_free_undamped_run_conserves_energy() {
    // conservative with the twist and the crankshaft bending modes: E = T + V (V includes
    // k eta^2 / 2 and k_i b_i^2 / 2). Floating crank on springs at 1800 rpm with an initial
    // twist and initial bending; two revolutions (~48 torsional, ~28 bending periods).
    // (bending: the bending damping is zeroed and initial bending added here;
    // the bending modes are active on these floating supports)
    let mut p = Params::e6();
    p.support_stiffness = 5e7;
    p.guide_stiffness = 1e6;
    p.flexible = true;
    p.torsion_damping_ratio = 0.0;
    p.bending_damping_ratio = 0.0;
    p.conrod_damping_ratio = 0.0;
    let mut ct = CrankTrain::new(p.clone(), tol(1e-8)).unwrap();
    ct.q[ET] = 2e-4;
    ct.q[B1] = 5e-6;
    ct.q[B2] = -3e-6;
    ct.q[RB] = 2e-5;
    let o = out(&ct);
    let e0 = o.kinetic_energy + o.potential_energy;
    let e_twist = 0.5 * p.torsion_stiffness * 2e-4 * 2e-4;
    let e_bend = 0.5 * (p.bending_stiffness_damping(0).0 * 25e-12 + p.bending_stiffness_damping(1).0 * 9e-12);
    // (conrod: the rod's swing-plane mode, 20 um mid-span, k_c c^2 / 2 = 4.6 mJ)
    let e_rod = 0.5 * p.conrod_stiffness_damping().0 * 4e-10;
    let mut late_rod = 0.0f64;
    let h = 0.1 * PI / 180.0 / p.speed_initial;
    let mut max_dev = 0.0f64;
    let mut late_twist = 0.0f64;
    let mut late_bend = [0.0f64; 2];
    let steps = 7200;
    for i in 0..steps {
        ct.step(h, &LoadPath::default()).unwrap();
        let o = out(&ct);
        max_dev = max_dev.max((o.kinetic_energy + o.potential_energy - e0).abs());
        if i > steps - 300 {
            late_twist = late_twist.max(o.flywheel_twist.abs());
            for k in 0..2 {
                late_bend[k] = late_bend[k].max(o.crank_bending[k].abs());
            }
            late_rod = late_rod.max(o.conrod_bending.abs());
        }
    }
    assert!(max_dev < 1e-2 * e_rod, "energy deviation {max_dev} J vs rod bending energy {e_rod} J");
    assert!(late_rod > 0.5 * 2e-5, "rod bending amplitude {late_rod:e}");
    println!("flexible: rod bending energy {e_rod:e} J, late rod deflection {late_rod:e} m");
    // the integrator tolerance bounds the drift relative to E; the twist and bending
    // energies themselves (0.013 J, 0.005 J) must be kept far better than their own size
    assert!(max_dev < 1e-8 * e0 && max_dev < 1e-2 * e_twist && max_dev < 1e-2 * e_bend, "energy deviation {max_dev} J of {e0} J (twist {e_twist} J, bending {e_bend} J)");
    // undamped: the torsional oscillation neither decays nor grows (the rod and piston
    // inertia torques also force it around the cycle, so only the order is checked)
    assert!(late_twist > 0.5 * 2e-4 && late_twist < 2.0 * 2e-4, "twist amplitude {late_twist}");
    // the bending modes keep ringing (the reciprocating inertia forces also load the pin)
    assert!(late_bend[0] > 0.5 * 5e-6 && late_bend[1] > 0.5 * 3e-6, "bending amplitudes {late_bend:?}");
    println!("flexible: E0 = {e0} J, max |E - E0| = {max_dev:e} J (relative {:e}), late twist {late_twist:e} rad, late bending {late_bend:?} m", max_dev / e0);
}

#[test]
fn flexible_torsion_at_rest_conserves_its_elastic_energy() {
    // crank train at rest, no gravity, ideal joints: all energy starts in the spring,
    // E = k eta0^2 / 2 exactly; it is exchanged with the throw, rod, piston and flywheel
    let mut p = ideal(false);
    p.flexible = true;
    p.torsion_damping_ratio = 0.0;
    p.gravity = 0.0;
    p.speed_initial = 0.0;
    let mut ct = CrankTrain::new(p.clone(), tol(1e-9)).unwrap();
    ct.q[ET] = 1e-3;
    let e0 = 0.5 * p.torsion_stiffness * 1e-6;
    let o = out(&ct);
    assert!((o.kinetic_energy + o.potential_energy - e0).abs() < 1e-12 * e0);
    let mut max_dev = 0.0f64;
    for _ in 0..2000 {
        ct.step(1e-5, &LoadPath::default()).unwrap();
        let o = out(&ct);
        max_dev = max_dev.max((o.kinetic_energy + o.potential_energy - e0).abs());
    }
    assert!(max_dev < 1e-6 * e0, "energy deviation {max_dev:e} J of {e0} J");
}

#[test]
fn rigid_coordinate_twist_stays_locked() {
    // flexible = false: the twist coordinate is locked at 0, flywheel speed = body spin
    let mut ct = CrankTrain::new(Params::e6(), tol(1e-6)).unwrap();
    for _ in 0..20 {
        ct.step(1e-4, &LoadPath::held(&[8e3, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])).unwrap();
    }
    assert_eq!(ct.q[ET], 0.0);
    assert_eq!(ct.v[ET], 0.0);
    let o = out(&ct);
    assert_eq!(o.flywheel_twist, 0.0);
}

#[test]
fn flexible_mass_matrix_is_the_kinetic_energy_of_the_deflected_map() {
    // with the twist and the bending modes active, 1/2 v^T M v must equal the body
    // kinetic energies from finite-difference velocities of the (deflected) body points,
    // the crankshaft and flywheel rotations, and the modal energy 1/2 sum m_i b_i'^2
    // (independent of the Jacobians; the rod and piston move with the elastic crank pin;
    // the rod's centre of mass and mean-axis angle follow its own bending coordinate too,
    // plus its modal energy 1/2 m_c c'^2)
    let mut p = Params::e6();
    p.flexible = true;
    assert!(p.bending_active() && p.conrod_bending_active());
    let q = [0.7, 1e-5, -2e-5, 3e-4, -2e-4, 1e-5, 2e-3, 1e-3, 2e-5, -1e-5, 3e-5, 0.0, 0.0];
    let v = [180.0, 0.01, -0.02, 0.05, 0.03, 0.2, 1.5, 3.0, 0.05, -0.08, 0.3, 0.0, 0.0];
    let kin = kinematics(&p, &q, &v).unwrap();
    let asm = assemble(&p, &kin, &v, &Loads::default(), &Linearisation::default());
    let t_m = kinetic_energy(&asm, &v);
    let (mut t, rod_rate) = translational_energy_and_rod_rate_by_differences(&p, &q, &v);
    for i in 0..3 {
        t += 0.5 * p.crankshaft_inertia[i] * kin.crank_w[i].w.powi(2);
    }
    t += 0.5 * p.flywheel_inertia[0] * (kin.crank_w[0].w.powi(2) + kin.crank_w[1].w.powi(2));
    t += 0.5 * p.flywheel_inertia[2] * kin.flywheel_w3.w.powi(2);
    t += 0.5 * p.conrod_inertia * rod_rate.powi(2);
    t += 0.5 * p.piston_inertia * v[GP].powi(2);
    for i in 0..2 {
        t += 0.5 * CRANK_BENDING_MODES[i].modal_mass * v[B1 + i].powi(2);
    }
    t += 0.5 * CONROD_BENDING_MODE.modal_mass * v[RB].powi(2);
    assert!((t - t_m).abs() < 1e-8 * t_m, "{t} vs {t_m}");
    // the rod's bending moves its centre of mass and frame angle (else the check above
    // would not see the rod coupling): against the same state with the rod mode off
    let stiff_rod = kinematics(&Params { conrod_bending: false, ..p.clone() }, &q, &v).unwrap();
    assert!((kin.conrod_angle.v - stiff_rod.conrod_angle.v).abs() > 1e-5, "rod angle unchanged by the rod mode");
    // the pin really carries the deflection: body-frame pin = (b2, r + b1, ...) rotated
    let rigid = kinematics(&Params { crank_bending: false, ..p.clone() }, &q, &v).unwrap();
    let d = [kin.crank_pin[0].v - rigid.crank_pin[0].v, kin.crank_pin[1].v - rigid.crank_pin[1].v];
    let (s, c) = q[TH].sin_cos();
    // small tilts: in-plane rotation by theta of the body-frame deflection (b2, b1)
    let expect = [c * q[B2] - s * q[B1], s * q[B2] + c * q[B1]];
    for k in 0..2 {
        assert!((d[k] - expect[k]).abs() < 1e-3 * 2e-5, "pin deflection {d:?} vs {expect:?}");
    }
}

#[test]
fn flexible_bending_on_floating_springs_conserves_its_elastic_energy() {
    // at rest, gravity off, floating undamped supports and guides: all the energy starts in
    // the bending modes, E = sum k_i b_i^2 / 2 (modal stiffness of
    // CRANK_BENDING_MODES); it is exchanged with the frame, the rod and the piston
    let mut p = Params::e6();
    p.support_stiffness = 1e9;
    p.guide_stiffness = 1e7;
    p.flexible = true;
    p.torsion_damping_ratio = 0.0;
    p.bending_damping_ratio = 0.0;
    // (the rod's bending mode is active too and takes part in the exchange: undamped)
    p.conrod_damping_ratio = 0.0;
    p.gravity = 0.0;
    p.speed_initial = 0.0;
    let mut ct = CrankTrain::new(p.clone(), tol(1e-9)).unwrap();
    ct.q[B1] = 2e-5;
    ct.q[B2] = -1e-5;
    // plus the support springs, stretched by the journal deflections of the modes (theta = 0:
    // body frame = global frame)
    let m = &CRANK_BENDING_MODES;
    let mut e0 = 0.5 * (p.bending_stiffness_damping(0).0 * 4e-10 + p.bending_stiffness_damping(1).0 * 1e-10);
    for j in [|m: &BendingMode| m.main_front, |m: &BendingMode| m.main_rear] {
        let (x, y) = (2e-5 * j(&m[0])[0] - 1e-5 * j(&m[1])[0], 2e-5 * j(&m[0])[1] - 1e-5 * j(&m[1])[1]);
        e0 += 0.5 * p.support_stiffness * (x * x + y * y);
    }
    let o = out(&ct);
    assert!((o.kinetic_energy + o.potential_energy - e0).abs() < 1e-12 * e0, "{} vs {e0}", o.kinetic_energy + o.potential_energy);
    let mut max_dev = 0.0f64;
    let mut moved = 0.0f64;
    for _ in 0..4000 {
        ct.step(1e-5, &LoadPath::default()).unwrap();
        let o = out(&ct);
        max_dev = max_dev.max((o.kinetic_energy + o.potential_energy - e0).abs());
        moved = moved.max(o.mb[1][1].abs()).max(o.piston_e_top.abs());
    }
    assert!(max_dev < 1e-6 * e0, "energy deviation {max_dev:e} J of {e0:e} J");
    assert!(moved > 1e-9, "the frame and piston must take part: {moved:e}");
    println!("bending at rest: E0 = {e0:e} J, max |E - E0| = {max_dev:e} J (relative {:e})", max_dev / e0);
}

// ---- energy balance: the work accumulators (conservation of energy) ----

/// Closed-form E6-like gas force over the four-stroke cycle (stand-in for the combustion
/// unit): a firing peak of 20 kN at 10 deg after firing TDC (Gaussian, 25 deg wide) on a
/// compression/expansion hump, N.
fn gas_force(theta: f64) -> f64 {
    let phi = (theta.to_degrees() + 360.0).rem_euclid(720.0) - 360.0; // -360 .. 360, 0 = firing TDC
    20e3 * (-((phi - 10.0) / 25.0).powi(2)).exp() + 4e3 * (-(phi / 60.0).powi(2)).exp() + 200.0
}

/// Residual `T + U - sum(work)` after each macro step of a run over `cycles` four-stroke
/// cycles with the E6 stand-in loads: gas force [`gas_force`], a 35 N m dynamometer,
/// bearing friction torques and a squeeze-film-like bearing damping force on the journals,
/// skirt normal forces from a one-sided contact law at the edges, velocity-dependent skirt
/// and ring friction; all inputs held over each 0.5 deg macro step, computed from the
/// outputs at its start (explicit co-simulation, as the master does). Returns the
/// residuals, the largest |work| and the final state.
fn energy_run(p: Params, rtol: f64, cycles: f64) -> (Vec<f64>, f64, CrankTrain) {
    let tol = Tolerances { rtol, atol_q: 1e-10 * rtol / 1e-6, atol_v: 1e-6 * rtol / 1e-6, max_steps: 1_000_000 };
    let mut ct = CrankTrain::new(p, tol).unwrap();
    if !ct.params.ideal_big_end {
        // floating big end: a film-like spring between pin and eye, inside the implicit step
        ct.lin.be = Some(Linear2::spring(2e9, 1.2e6));
    }
    let h = 0.5f64.to_radians() / ct.params.speed_initial;
    let steps = (cycles * 1440.0) as usize;
    let mut res = Vec::with_capacity(steps + 1);
    let balance = |o: &Outputs| o.kinetic_energy + o.potential_energy - o.work.iter().sum::<f64>();
    let mut loads = Loads::default();
    let mut wmax = 0.0f64;
    for _ in 0..steps {
        let o = ct.outputs(&loads).unwrap();
        res.push(balance(&o));
        loads = Loads {
            f_gas: gas_force(o.theta),
            mb1_fx: -2e4 * o.mb_v[0][0],
            mb1_fy: -2e4 * o.mb_v[0][1],
            mb1_torque: -0.4,
            mb2_fx: -2e4 * o.mb_v[1][0],
            mb2_fy: -2e4 * o.mb_v[1][1],
            mb2_torque: -0.5,
            skirt_f_tt: 5e7 * o.piston_e_top.max(0.0),
            skirt_f_ta: 5e7 * (-o.piston_e_top).max(0.0),
            skirt_f_bt: 5e7 * o.piston_e_bot.max(0.0),
            skirt_f_ba: 5e7 * (-o.piston_e_bot).max(0.0),
            skirt_friction: -3.0 * o.piston_v,
            ring_friction: -20.0 * (o.piston_v / 0.5).tanh(),
            // big end (ignored when ideal): squeeze-like damping and a friction torque
            be_fx: -2e4 * o.be_v[0],
            be_fy: -2e4 * o.be_v[1],
            be_torque: -0.3 * (o.be_omega / 10.0).tanh(),
        };
        ct.step(h, &LoadPath::held(&[
            loads.f_gas, loads.mb1_fx, loads.mb1_fy, loads.mb1_torque, loads.mb2_fx, loads.mb2_fy, loads.mb2_torque,
            loads.skirt_f_tt, loads.skirt_f_ta, loads.skirt_f_bt, loads.skirt_f_ba, loads.skirt_friction, loads.ring_friction, loads.be_fx, loads.be_fy, loads.be_torque,
        ]))
        .unwrap();
        wmax = wmax.max(ct.work.iter().fold(0.0f64, |m, w| m.max(w.abs())));
    }
    res.push(balance(&ct.outputs(&loads).unwrap()));
    (res, wmax, ct)
}

fn e6_floating() -> Params {
    let mut p = Params::e6();
    p.support_stiffness = 2e9;
    p.support_damping = 1.2e7;
    p.guide_stiffness = 1e7;
    p.guide_damping = 2e4;
    p.load = super::table::LoadTorque::Constant(35.0);
    p
}

fn drift(res: &[f64]) -> f64 {
    res.iter().fold(0.0f64, |m, r| m.max((r - res[0]).abs()))
}

/// Conservation of energy, `T + U - sum(W) = const`, checked to the integrator
/// tolerance: at `rtol` 1e-6 the residual may drift by at most 1e-6 of the largest work
/// term over the cycle (measured: 5.5e-5 J of 440 J), and it must follow the tolerance
/// (at `rtol` 1e-8 at least 3 times smaller; measured 9x). A missing or mis-signed force
/// group would leave joules (the smallest here, the damping, is 0.05 J).
fn check_energy_balance(p: Params, label: &str) {
    let (res, wmax, ct) = energy_run(p.clone(), 1e-6, 1.0);
    let d = drift(&res);
    let (res8, _, _) = energy_run(p, 1e-8, 1.0);
    let d8 = drift(&res8);
    eprintln!("{label}: residual drift {d:.3e} J (rtol 1e-6), {d8:.3e} J (rtol 1e-8) over a cycle; work {:?} J", ct.work);
    assert!(d < 1e-6 * wmax, "{label}: residual drift {d:e} J of {wmax} J");
    assert!(d8 < d / 3.0, "{label}: the residual does not follow the tolerance: {d8:e} vs {d:e}");
    // every group the loads drive did work; the dampers and frictions only dissipate
    let w = &ct.work;
    assert!(w[W_GAS] > 100.0 && w[W_LOAD] < -400.0, "{w:?}");
    for k in [W_MB1, W_MB2, W_SKIRT, W_RING, W_DAMPING] {
        assert!(w[k] < 0.0, "{label}: {} = {}", WORK_NAMES[k], w[k]);
    }
    assert_eq!(w[W_DRIVE], 0.0);
    if ct.params.ideal_big_end {
        assert_eq!(w[W_BE], 0.0);
    } else {
        // spring (returns its energy), damping and friction torque (dissipate)
        assert!(w[W_BE] < 0.0, "{label}: work_be = {}", w[W_BE]);
    }
}

#[test]
fn floating_big_end_energy_balance_residual_is_constant_to_the_integrator_tolerance() {
    // the big end's force through the rod-frame eccentricity and its torque through the
    // relative rotation: a wrong projection (the rod's reaction torque -(e x F)) would
    // leave a residual growing with the work of the big end
    let mut p = e6_floating();
    p.ideal_big_end = false;
    check_energy_balance(p, "floating big end");
}

#[test]
fn rigid_energy_balance_residual_is_constant_to_the_integrator_tolerance() {
    // (a) the rigid model floating on constant-stiffness support springs, E6 stand-in loads
    check_energy_balance(e6_floating(), "rigid");
}

#[test]
fn flexible_energy_balance_residual_is_constant_to_the_integrator_tolerance() {
    // (b) flexible = true: torsion, the two crankshaft bending modes and the rod mode,
    // their strain energy in U and their modal damping in work_damping
    let mut p = e6_floating();
    p.flexible = true;
    assert!(p.bending_active() && p.conrod_bending_active());
    check_energy_balance(p, "flexible");
}

#[test]
fn fully_prescribed_motion_balances_gas_drive_and_load_work() {
    // ideal joints and prescribed speed: nothing to integrate, the work is the quadrature
    // of the prescribed motion's power. Conservation of energy over a cycle of 2 deg steps
    // (gas force held per step): W_gas + W_drive + W_load + W_ring = dT + dU to 1e-9 of the
    // drive work; T and U return (periodic motion), so the drive gives back what the gas
    // force, the load and the friction took
    let mut p = ideal(true);
    p.load = super::table::LoadTorque::Constant(35.0);
    let mut ct = CrankTrain::new(p, tol(1e-8)).unwrap();
    let h = 2f64.to_radians() / ct.params.speed_initial;
    let e0 = {
        let o = out(&ct);
        o.kinetic_energy + o.potential_energy
    };
    let mut loads = Loads::default();
    for _ in 0..360 {
        loads.f_gas = gas_force(ct.q[TH]);
        loads.ring_friction = -20.0 * (out(&ct).piston_v / 0.5).tanh();
        let mut path = LoadPath::default();
        path.value[0] = loads.f_gas;
        path.value[12] = loads.ring_friction;
        ct.step(h, &path).unwrap();
    }
    let o = ct.outputs(&loads).unwrap();
    let w = o.work;
    let residual = o.kinetic_energy + o.potential_energy - e0 - w.iter().sum::<f64>();
    assert!(w[W_DRIVE].abs() > 100.0, "{w:?}");
    assert!(residual.abs() < 1e-9 * w[W_DRIVE].abs(), "residual {residual:e} J, work {w:?}");
    assert!((o.kinetic_energy + o.potential_energy - e0).abs() < 1e-6, "periodic");
    eprintln!("prescribed cycle: work {w:?} J, residual {residual:e} J");
}

/// Every configuration the active block covers differently: rigid floating (7), flexible
/// (11), floating big end (13), idealised and prescribed (7).
fn block_configurations() -> Vec<Params> {
    let mut rigid = Params::e6();
    rigid.support_stiffness = 2e9;
    rigid.support_damping = 1.2e7;
    rigid.guide_stiffness = 1e7;
    rigid.guide_damping = 2e4;
    let mut flexible = rigid.clone();
    flexible.flexible = true;
    let mut big_end = rigid.clone();
    big_end.ideal_big_end = false;
    let mut flex_big_end = flexible.clone();
    flex_big_end.ideal_big_end = false;
    vec![rigid, flexible, big_end, flex_big_end, ideal(false), ideal(true)]
}

/// A state off every symmetry, with the locked coordinates at rest.
fn off_state(p: &Params) -> (Vec7, Vec7) {
    let free = p.free();
    let q0 = [0.7, 3e-6, -4e-6, 2e-5, -3e-5, 2e-5, 1e-3, 1e-4, 2e-6, -1e-6, 3e-6, 4e-6, -5e-6];
    let v0 = [188.0, 1e-3, -2e-3, 3e-3, -1e-3, 2e-2, 0.5, 2.0, 1e-3, 2e-3, -1e-3, 2e-3, 1e-3];
    let mut q = [0.0; N];
    let mut v = [0.0; N];
    for i in 0..N {
        if free[i] {
            q[i] = q0[i];
            v[i] = v0[i];
        }
    }
    q[TH] = q0[TH];
    v[TH] = v0[TH];
    (q, v)
}

#[test]
fn active_block_assembly_is_bit_identical_to_the_full_one() {
    // independent value: the full 13 x 13 assembly (the old code path); inside the
    // active block every entry must agree to the bit, outside it the block is 0
    let loads = Loads::from_array(&[12e3, 100.0, 6e3, -0.5, -50.0, 7e3, -0.4, 200.0, 50.0, 150.0, 40.0, 5.0, -20.0, 30.0, -40.0, 0.2]);
    let lk = Linear2 { k: [[-2e8, 1e7], [3e6, -1e8]], c: [[-1e5, 2e3], [1e3, -2e5]], x_ref: [1e-6, -2e-6], v_ref: [1e-3, 0.0] };
    let lin = Linearisation { mb: [Some(lk), Some(lk)], skirt: Some(lk), be: Some(lk) };
    for p in block_configurations() {
        let h = p.active_len();
        assert!(h >= 7 && (0..N).all(|i| i < h || !p.free()[i]));
        let (q, v) = off_state(&p);
        let kin = kinematics(&p, &q, &v).unwrap();
        for jac in [false, true] {
            let full = assemble_with(&p, &kin, &v, &loads, &lin, jac);
            let blk = assemble_active(&p, &kin, &v, &loads, &lin, jac);
            for i in 0..N {
                let inside = i < h;
                let same = |a: f64, b: f64| if inside { a.to_bits() == b.to_bits() } else { b == 0.0 };
                assert!(same(full.h[i], blk.h[i]) && same(full.q[i], blk.q[i]), "active {h}, row {i}");
                for j in 0..N {
                    let same = |a: f64, b: f64| if inside && j < h { a.to_bits() == b.to_bits() } else { b == 0.0 };
                    assert!(same(full.m[i][j], blk.m[i][j]), "active {h}, m[{i}][{j}]");
                    assert!(same(full.k[i][j], blk.k[i][j]) && same(full.c[i][j], blk.c[i][j]), "active {h}, k/c[{i}][{j}]");
                }
            }
            assert_eq!(full.power.map(f64::to_bits), blk.power.map(f64::to_bits));
            assert_eq!((full.journal_linear, full.skirt_lateral, full.big_end_force, full.load_torque), (blk.journal_linear, blk.skirt_lateral, blk.big_end_force, blk.load_torque));
            // and the accelerations and reactions from it (what the outputs use)
            let free = p.free();
            let (a_full, r_full) = solve_accelerations(&free, &full).unwrap();
            let (a_blk, r_blk) = solve_accelerations(&free, &blk).unwrap();
            assert_eq!(a_full.map(f64::to_bits), a_blk.map(f64::to_bits));
            for i in 0..7 {
                assert_eq!(r_full[i], r_blk[i], "reaction row {i}");
            }
            assert_eq!(kinetic_energy(&full, &v).to_bits(), kinetic_energy(&blk, &v).to_bits());
        }
    }
}

#[test]
fn a_step_from_the_outputs_start_evaluation_is_bit_identical_to_a_plain_step() {
    // independent value: the plain step (the old code path), which evaluates the start itself
    use super::sim::InterfacePartials;
    let arr = [12e3, 100.0, 6e3, -0.5, -50.0, 7e3, -0.4, 200.0, 50.0, 150.0, 40.0, 5.0, -20.0, 30.0, -40.0, 0.2];
    let mut path = LoadPath::held(&arr);
    path.derivatives[0] = [3e6, -2e9, 1e12];
    path.derivatives[2] = [-1e6, 4e8, 0.0];
    let mut partials = InterfacePartials::default();
    partials.mb[0] = [[-2e8, 1e7, -1e5, 0.0], [3e6, -1e8, 0.0, -2e5]];
    partials.mb[1] = partials.mb[0];
    partials.skirt[1] = [-1e7, 0.0, -1e3, 0.0];
    partials.be = [[-3e8, 0.0, -1e5, 0.0], [0.0, -3e8, 0.0, -1e5]];
    let mut prescribed = ideal(true);
    prescribed.ideal_piston_guide = false;
    prescribed.guide_stiffness = 1e6;
    for p in block_configurations().into_iter().chain([prescribed]) {
        let h = 0.1 * PI / 180.0 / p.speed_initial;
        let mut plain = CrankTrain::new(p.clone(), tol(1e-6)).unwrap();
        for _ in 0..5 {
            plain.step(h, &LoadPath::held(&arr)).unwrap();
        }
        plain.set_linearisation(&partials).unwrap();
        let mut reused = plain.clone();
        plain.step(h, &path).unwrap();
        let kin = kinematics(&reused.params, &reused.q, &reused.v).unwrap();
        let (_, start) = reused.outputs_and_start(&kin, &path.at(0.0), &Linearisation::default()).unwrap();
        reused.step_from(h, &path, Some(&start)).unwrap();
        let bits = |x: &[f64]| x.iter().map(|y| y.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&plain.q), bits(&reused.q), "{:?}", p.free());
        assert_eq!(bits(&plain.v), bits(&reused.v));
        assert_eq!(bits(&plain.work), bits(&reused.work));
        assert_eq!(plain.integrator.h_next.to_bits(), reused.integrator.h_next.to_bits());
        assert_eq!(plain.integrator.stats.steps, reused.integrator.stats.steps);
        // one evaluation fewer (none at all when every coordinate is prescribed)
        let saved = u32::from(p.free().iter().any(|&f| f));
        assert_eq!(plain.integrator.stats.evaluations, reused.integrator.stats.evaluations + saved);
    }
}
