//! The crankshaft bending modes of the flexible crank train against
//! flexbody, the independent finite-element source: the mode constants, the
//! free-free ringing, and the crank on stiff journal supports carrying the rod and
//! piston against a Ritz eigen-analysis assembled here from flexbody's FE matrices.

use crank_train::physics::integrator::Tolerances;
use crank_train::physics::model::{LoadPath, Params, AX, AY, B1, B2, BENDING_GYROSCOPIC, CRANK_BENDING_MODES, TH, X0, Y0};
use crank_train::physics::sim::CrankTrain;
use common::crossing_frequency;

mod common;
use flexbody::e6::{self, Part};
use flexbody::eigen::Modes;
use flexbody::fe::{rigid_modes, rigid_properties, MassKind};
use nalgebra::{DMatrix, SymmetricEigen};
use std::f64::consts::PI;

fn crank() -> (Part, Modes) {
    let part = e6::crankshaft(&e6::CrankshaftDims::default()).unwrap();
    let modes = part.free_modes().unwrap();
    (part, modes)
}

fn node(part: &Part, name: &str) -> usize {
    part.interface.iter().find(|(n, _)| n == name).unwrap().1
}

/// flexbody mode index (after the six rigid-body modes) and the pin component the
/// crank train scales to 1: mode 1 bends in the throw plane (pin along y), mode 2
/// normal to it (pin along x).
const MODES: [(usize, usize); 2] = [(6, 1), (7, 0)];

#[test]
fn mode_constants_are_flexbodys_free_free_modes() {
    // expected: flexbody::e6's crankshaft, free-free consistent-mass modes 7 and 8,
    // each scaled to unit crank-pin deflection along its dominant direction
    let (part, modes) = crank();
    for (i, &(j, dom)) in MODES.iter().enumerate() {
        let c = &CRANK_BENDING_MODES[i];
        let phi = modes.shapes.column(j);
        let s = phi[6 * node(&part, "crank_pin") + dom];
        assert!((modes.frequency_hz(j) / c.frequency_hz - 1.0).abs() < 1e-9, "mode {i}: {} Hz", modes.frequency_hz(j));
        assert!((1.0 / (s * s) / c.modal_mass - 1.0).abs() < 1e-9, "mode {i}: modal mass {}", 1.0 / (s * s));
        for (name, shape) in [("main_front", c.main_front), ("crank_pin", c.crank_pin), ("main_rear", c.main_rear), ("flywheel", c.flywheel_seat)] {
            let n = node(&part, name);
            for d in 0..3 {
                let x = phi[6 * n + d] / s;
                assert!((x - shape[d]).abs() < 1e-9, "mode {i} {name}[{d}]: flexbody {x:e} vs constant {:e}", shape[d]);
            }
        }
        // the mode is M-orthogonal to the rigid-body modes (mean-axis frame): R^T M phi = 0
        let (_, m) = part.model.assemble(MassKind::Consistent).unwrap();
        let r = rigid_modes(&part.model.nodes);
        let coupling = r.transpose() * &m * phi;
        assert!(coupling.amax() < 1e-9, "rigid-elastic coupling {coupling}");
    }
    // the thesis values (Table 6.3 FE: 415 Hz, 513 Hz) within 5 %
    assert!((CRANK_BENDING_MODES[0].frequency_hz / 415.0 - 1.0).abs() < 0.05);
    assert!((CRANK_BENDING_MODES[1].frequency_hz / 513.0 - 1.0).abs() < 0.05);
}

/// The crankshaft alone: FE mass properties, massless flywheel (its polar inertia kept
/// for the twist coordinate), massless rod and piston on the ideal guide, gravity off.
fn crank_only() -> Params {
    let (part, _) = crank();
    let (_, m) = part.model.assemble(MassKind::Consistent).unwrap();
    let r = rigid_modes(&part.model.nodes);
    let (mass, com, _, jc) = rigid_properties(&(r.transpose() * &m * &r));
    let mut p = Params::e6();
    p.crankshaft_mass = mass;
    p.crankshaft_com = [com.x, com.y, com.z];
    p.crankshaft_inertia = [jc[(0, 0)], jc[(1, 1)], jc[(2, 2)]];
    p.flywheel_mass = 0.0;
    // massless flywheel keeping its polar inertia for the twist coordinate; the transverse
    // moments of a thin disc (Izz / 2 each, the least a body with this Izz can have)
    p.flywheel_inertia = [1.227314, 1.227314, 2.454628];
    p.conrod_mass = 0.0;
    p.conrod_inertia = 0.0;
    p.piston_mass = 0.0;
    p.piston_inertia = 0.0;
    p.ideal_piston_guide = true;
    p.gravity = 0.0;
    p.speed_initial = 0.0;
    p.flexible = true;
    // the crankshaft's modes alone: the rod's own bending mode (tests/conrod_bending.rs) off
    p.conrod_bending = false;
    p
}

fn tol() -> Tolerances {
    Tolerances { rtol: 1e-9, atol_q: 1e-15, atol_v: 1e-11, max_steps: 100_000 }
}

#[test]
fn free_free_crank_rings_at_the_flexbody_frequencies_with_modal_damping() {
    // unsupported crankshaft, no rod, piston or flywheel mass: in the mean-axis frame the
    // modes decouple from the rigid motion, so each rings at its free-free frequency
    // (flexbody's FE eigen-analysis) damped: f sqrt(1 - zeta^2), envelope exp(-zeta w t)
    let mut p = crank_only();
    p.prescribed_speed = false;
    let zeta = 0.01;
    p.bending_damping_ratio = zeta;
    let mut ct = CrankTrain::new(p.clone(), tol()).unwrap();
    ct.q[B1] = 1e-5;
    ct.q[B2] = -1e-5;
    let h = 2e-5;
    let (mut t, mut b) = (Vec::new(), [Vec::new(), Vec::new()]);
    for k in 1..=3000 {
        ct.step(h, &LoadPath::default()).unwrap();
        t.push(k as f64 * h);
        b[0].push(ct.q[B1]);
        b[1].push(ct.q[B2]);
    }
    let (_, modes) = crank();
    for i in 0..2 {
        let f = modes.frequency_hz(MODES[i].0);
        let fd = f * (1.0 - zeta * zeta).sqrt();
        let f_sim = crossing_frequency(&t, &b[i]);
        // 1e-6 (README: "free-free within 1e-6"): the agreement observed is 5e-7; the
        // bound leaves a factor 2 for another platform's step sequence, and a modal mass
        // or stiffness off by 2e-6 (a frequency off by 1e-6) fails
        assert!((f_sim / fd - 1.0).abs() < 1e-6, "mode {i}: crank train {f_sim} Hz vs flexbody {fd} Hz");
        // envelope over 20 periods (window maxima one period wide, same phase)
        let pd = 1.0 / fd;
        let amp = |a: f64| t.iter().zip(&b[i]).filter(|(tt, _)| **tt >= a && **tt < a + pd).fold(0.0f64, |m, (_, x)| m.max(x.abs()));
        let ratio = amp(20.0 * pd) / amp(0.0);
        let expected = (-zeta * 2.0 * PI * f * 20.0 * pd).exp();
        assert!((ratio / expected - 1.0).abs() < 5e-3, "mode {i}: decay {ratio} vs {expected}");
        eprintln!("free-free mode {}: crank train {f_sim:.4} Hz, flexbody {f:.4} Hz (damped {fd:.4}), decay {ratio:.5} vs {expected:.5}", i + 1);
    }
    // the rigid coordinates stay at rest (no rigid-elastic coupling in the mean-axis frame)
    for k in [TH, X0, Y0, AX, AY] {
        assert!(ct.q[k].abs() < 1e-12, "q[{k}] = {:e}", ct.q[k]);
    }
}

/// Ritz model of the crankshaft assembled from flexbody's FE matrices in the basis
/// `[X, Y translation, rotation about X, Y (about the origin), mode 1, mode 2]`
/// (the crank train's free coordinates with theta locked), with isotropic springs
/// `k_s` on the journal-node X/Y translations and the rod and piston lumped at the
/// crank pin by the slider-crank linearised at TDC on the ideal guide (massless
/// piston X): pin-X mass `m_r (1 - kappa)^2 + I_r / L^2` (rod centre of mass at
/// `kappa L`, rod angle `x_pin / L`), pin-Y mass `m_r + m_p`.
/// Returns `(omega^2, eigenvectors)` in those coordinates (mass-normalised FE modes).
/// The flywheel of `p` (if it has mass) rides on the frame: its mass at `(0, 0, flywheel_z)`
/// and tilt inertias add to the rigid block (crank train convention, model.rs docs).
fn ritz(k_s: f64, p: &Params) -> (Vec<f64>, DMatrix<f64>) {
    let (part, modes) = crank();
    let (k, m) = part.model.assemble(MassKind::Consistent).unwrap();
    let r = rigid_modes(&part.model.nodes);
    let mut t = DMatrix::zeros(k.nrows(), 6);
    for (c, col) in [0usize, 1, 3, 4].iter().enumerate() {
        t.set_column(c, &r.column(*col));
    }
    t.set_column(4, &modes.shapes.column(6));
    t.set_column(5, &modes.shapes.column(7));
    let mut mr = t.transpose() * &m * &t;
    let mut kr = t.transpose() * &k * &t;
    for name in ["main_front", "main_rear"] {
        let n = node(&part, name);
        for d in 0..2 {
            let row = t.row(6 * n + d);
            kr += k_s * row.transpose() * row;
        }
    }
    let kappa = p.conrod_com_from_big_end / p.conrod_length;
    let pin_mass = [p.conrod_mass * (1.0 - kappa).powi(2) + p.conrod_inertia / p.conrod_length.powi(2), p.conrod_mass + p.piston_mass];
    let n = node(&part, "crank_pin");
    for (d, mass) in pin_mass.into_iter().enumerate() {
        let row = t.row(6 * n + d);
        mr += mass * row.transpose() * row;
    }
    // flywheel on the frame: centre velocity (X' + zf ry', Y' - zf rx'), tilt rates rx', ry'
    let zf = p.flywheel_z;
    let mut tx = DMatrix::zeros(1, 6);
    tx[(0, 0)] = 1.0;
    tx[(0, 3)] = zf;
    let mut ty = DMatrix::zeros(1, 6);
    ty[(0, 1)] = 1.0;
    ty[(0, 2)] = -zf;
    mr += p.flywheel_mass * (tx.transpose() * &tx + ty.transpose() * &ty);
    mr[(2, 2)] += p.flywheel_inertia[0];
    mr[(3, 3)] += p.flywheel_inertia[1];
    // K phi = w^2 M phi via M = L L^T, A = L^-1 K L^-T
    let l = mr.clone().cholesky().unwrap().l();
    let li = l.clone().try_inverse().unwrap();
    let a = &li * &kr * li.transpose();
    let e = SymmetricEigen::new((&a + a.transpose()) * 0.5);
    let vecs = li.transpose() * &e.eigenvectors;
    (e.eigenvalues.iter().copied().collect(), vecs)
}

#[test]
fn supported_crank_with_rod_and_piston_matches_an_independent_ritz_eigen_analysis() {
    // journals on stiff isotropic springs (1e9 N/m), theta locked at TDC, the E6 rod and
    // piston on the ideal guide, no damping: started in a Ritz eigenvector (independent
    // eigen-analysis above), the crank train must oscillate in that mode alone at its frequency
    let k_s = 1e9;
    let mut p = crank_only();
    p.prescribed_speed = true;
    p.conrod_mass = 2.01;
    p.conrod_inertia = e6_data::inertia::CONROD_IZZ_COM;
    p.conrod_com_from_big_end = e6_data::inertia::CONROD_COM_FROM_BIG_END;
    p.piston_mass = 0.45;
    p.piston_inertia = 0.000462;
    p.support_stiffness = k_s;
    p.bending_damping_ratio = 0.0;
    let (w2, vecs) = ritz(k_s, &p);
    let (part, modes) = crank();
    let pin = node(&part, "crank_pin");
    // scaling of the crank train's bending coordinates: b = phi_pin * e
    let scale = [modes.shapes[(6 * pin + 1, 6)], modes.shapes[(6 * pin, 7)]];
    let mut x0 = [0.0; 10];
    let mut expect_hz = [0.0; 2];
    for (i, coord) in [B1, B2].into_iter().enumerate() {
        // the bending-dominated eigenvector: largest modal participation in mode i
        let j = (0..6).max_by(|&a, &b| vecs[(4 + i, a)].abs().partial_cmp(&vecs[(4 + i, b)].abs()).unwrap()).unwrap();
        expect_hz[i] = w2[j].sqrt() / (2.0 * PI);
        let amp = 1e-5 / (vecs[(4 + i, j)] * scale[i]);
        for (c, k) in [X0, Y0, AX, AY].into_iter().enumerate() {
            x0[k] += amp * vecs[(c, j)];
        }
        x0[coord] += amp * vecs[(4 + i, j)] * scale[i];
    }
    let mut ct = CrankTrain::new(p.clone(), tol()).unwrap();
    for k in [X0, Y0, AX, AY, B1, B2] {
        ct.q[k] = x0[k];
    }
    let h = 1e-5;
    let (mut t, mut b) = (Vec::new(), [Vec::new(), Vec::new()]);
    let mut late_rigid = [0.0f64; 4];
    let steps = 6000;
    for k in 1..=steps {
        ct.step(h, &LoadPath::default()).unwrap();
        t.push(k as f64 * h);
        b[0].push(ct.q[B1]);
        b[1].push(ct.q[B2]);
        if k > steps - 300 {
            for (c, i) in [X0, Y0, AX, AY].into_iter().enumerate() {
                late_rigid[c] = late_rigid[c].max(ct.q[i].abs());
            }
        }
    }
    // the journal springs couple the modes to the frame: the eigenvector's frame
    // components (X0, Y0, alpha, beta) must keep their amplitudes too (a wrong journal
    // deflection would beat against the rigid-body modes at 1350-1790 Hz)
    for (c, k) in [X0, Y0, AX, AY].into_iter().enumerate() {
        assert!(x0[k].abs() > 1e-9, "frame component {k} not excited: {:e}", x0[k]);
        assert!((late_rigid[c] / x0[k].abs() - 1.0).abs() < 1e-2, "frame coordinate {k}: late {:e} vs initial {:e}", late_rigid[c], x0[k]);
    }
    for i in 0..2 {
        let f = crossing_frequency(&t, &b[i]);
        // 1e-6, as free-free (observed 2-3e-7; README "on stiff journal springs ... within 1e-6")
        assert!((f / expect_hz[i] - 1.0).abs() < 1e-6, "mode {i}: crank train {f} Hz vs Ritz {} Hz", expect_hz[i]);
        // single-mode motion: no beating, the amplitude stays 1e-5 m to the end
        let late = b[i][b[i].len() - 300..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!((late / 1e-5 - 1.0).abs() < 2e-3, "mode {i}: late amplitude {late:e}");
        // the supports and the rod/piston shift the frequency well away from free-free
        let ff = CRANK_BENDING_MODES[i].frequency_hz;
        assert!((f / ff - 1.0).abs() > 0.01, "mode {i}: {f} Hz vs free-free {ff} Hz");
        eprintln!("supported mode {}: crank train {f:.4} Hz, Ritz {:.4} Hz, free-free {ff:.4} Hz, late amplitude {late:e} m", i + 1, expect_hz[i]);
    }
}

/// Rotating-frame elastic equations of flexbody::modal (its general elastic equation,
/// module docs) for spin Omega about z, mass-normalised modes:
/// `e'' + Omega (G_z - G_z^T) e' + (K - c_h Omega^2 H_zz) e = 0` with `G_z`, `H_zz` from
/// the FE mass matrix (`c_h` = 0 drops the centrifugal term): the centrifugal potential
/// of a spin about z is `-1/2 Omega^2 sum m (u_x^2 + u_y^2)` = `-1/2 Omega^2 e^T H_zz e`.
/// Returns the two frequencies (Hz, ascending) from the 4x4 state matrix and `G_z`.
fn rotating_frame(omega: f64, c_h: f64) -> ([f64; 2], DMatrix<f64>) {
    let (part, modes) = crank();
    let (_, m) = part.model.assemble(MassKind::Consistent).unwrap();
    let phi = modes.shapes.columns(6, 2).into_owned();
    let e = [0, 1, 2].map(|a| flexbody::modal::cross_field(a, &phi));
    let gz = phi.transpose() * &m * &e[2];
    let h = e[2].transpose() * &m * &e[2];
    let w = [0, 1].map(|i| 2.0 * PI * modes.frequency_hz(6 + i));
    let mut a = DMatrix::zeros(4, 4);
    for i in 0..2 {
        a[(i, 2 + i)] = 1.0;
        for j in 0..2 {
            let k = if i == j { w[i] * w[i] } else { 0.0 } - c_h * omega * omega * h[(i, j)];
            a[(2 + i, j)] = -k;
            a[(2 + i, 2 + j)] = -omega * (gz[(i, j)] - gz[(j, i)]);
        }
    }
    let mut f: Vec<f64> = a.complex_eigenvalues().iter().map(|l| l.im.abs() / (2.0 * PI)).collect();
    f.sort_by(|x, y| x.partial_cmp(y).unwrap());
    f.dedup_by(|x, y| (*x - *y).abs() < 1e-6 * *y);
    assert_eq!(f.len(), 2, "{f:?}");
    ([f[0], f[1]], gz)
}

#[test]
fn gyroscopic_constant_is_flexbodys_invariant_and_the_neglected_centrifugal_term_is_small() {
    // BENDING_GYROSCOPIC = (G_z[0][1] - G_z[1][0]) / (phi_pin_1 phi_pin_2), flexbody's invariant
    let (part, modes) = crank();
    let pin = node(&part, "crank_pin");
    let s = [modes.shapes[(6 * pin + 1, 6)], modes.shapes[(6 * pin, 7)]];
    let omega = 1800.0 * PI / 30.0;
    let (f_g, gz) = rotating_frame(omega, 0.0);
    let g = (gz[(0, 1)] - gz[(1, 0)]) / (s[0] * s[1]);
    assert!((g / BENDING_GYROSCOPIC - 1.0).abs() < 1e-9, "{g} vs {BENDING_GYROSCOPIC}");
    // the modelled split at 1800 rpm (model.rs docs and README: 415.7 / 521.9 Hz; a
    // regression pin of this eigen-analysis's output at the printed rounding, the crank
    // train's ringing at these frequencies is the independent check,
    // spinning_free_free_crank_rings_at_the_rotating_frame_frequencies) and the size of the
    // neglected centrifugal softening (docs: -0.2 %, -0.1 %; below 0.3 %)
    let (f_gh, _) = rotating_frame(omega, 1.0);
    assert!((f_g[0] - 415.7).abs() < 0.05 && (f_g[1] - 521.9).abs() < 0.05, "{f_g:?}");
    let shift = [0, 1].map(|i| f_gh[i] / f_g[i] - 1.0);
    assert!(shift.iter().all(|s| *s < 0.0 && *s > -3e-3), "{shift:?}");
    eprintln!("rotating frame at 1800 rpm: with Coriolis {f_g:?} Hz, plus centrifugal {f_gh:?} Hz ({:+.3} %, {:+.3} %)", 100.0 * shift[0], 100.0 * shift[1]);
}

#[test]
fn spinning_free_free_crank_rings_at_the_rotating_frame_frequencies() {
    // the unsupported crankshaft (no rod, piston or flywheel mass) spinning freely at
    // 1800 rpm, undamped: started in a rotating-frame eigenvector of the Coriolis-coupled
    // pair (K - w^2 I + i w Omega Gs) u = 0, u = (1, i beta), beta = (w_1^2 - w^2) / (w Omega Gs_01)
    // (real motion e_1 = cos wt, e_2 = -beta sin wt), each must ring alone at its
    // frequency from the independent 4x4 eigen-analysis above
    let omega = 1800.0 * PI / 30.0;
    let (f_g, gz) = rotating_frame(omega, 0.0);
    let (part, modes) = crank();
    let pin = node(&part, "crank_pin");
    let s = [modes.shapes[(6 * pin + 1, 6)], modes.shapes[(6 * pin, 7)]];
    let gs01 = gz[(0, 1)] - gz[(1, 0)];
    let w1 = 2.0 * PI * modes.frequency_hz(6);
    for (i, f) in f_g.into_iter().enumerate() {
        let w = 2.0 * PI * f;
        let beta = (w1 * w1 - w * w) / (w * omega * gs01);
        let mut p = crank_only();
        p.speed_initial = omega;
        p.bending_damping_ratio = 0.0;
        let mut ct = CrankTrain::new(p, tol()).unwrap();
        // e_1 = A cos wt, e_2 = -A beta sin wt; b = s e; amplitude of b_1 = 1e-5 m
        let amp = 1e-5 / s[0];
        ct.q[B1] = s[0] * amp;
        ct.v[B2] = -s[1] * amp * beta * w;
        let h = 1e-5;
        let (mut t, mut b1) = (Vec::new(), Vec::new());
        for k in 1..=4000 {
            ct.step(h, &LoadPath::default()).unwrap();
            t.push(k as f64 * h);
            b1.push(ct.q[B1]);
        }
        let f_sim = crossing_frequency(&t, &b1);
        let late = b1[b1.len() - 300..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // 1e-6, as free-free (observed 2-4e-7)
        assert!((f_sim / f - 1.0).abs() < 1e-6, "mode {i}: crank train {f_sim} Hz vs rotating frame {f} Hz");
        assert!((late / 1e-5 - 1.0).abs() < 3e-3, "mode {i}: late amplitude {late:e} (beating: wrong coupling)");
        eprintln!("spinning mode {}: crank train {f_sim:.4} Hz, rotating-frame eigen {f:.4} Hz, late amplitude {late:e} m", i + 1);
    }
}

/// Ritz frequencies (Hz, elastic only) of `part` in the basis of its six rigid-body
/// modes and the given extra columns (FE consistent mass).
fn ritz_hz(part: &Part, extra: &[nalgebra::DVectorView<f64>]) -> Vec<f64> {
    let (k, m) = part.model.assemble(MassKind::Consistent).unwrap();
    let r = rigid_modes(&part.model.nodes);
    let mut t = DMatrix::zeros(k.nrows(), 6 + extra.len());
    for c in 0..6 {
        t.set_column(c, &r.column(c));
    }
    for (c, x) in extra.iter().enumerate() {
        t.set_column(6 + c, x);
    }
    let (mr, kr) = (t.transpose() * &m * &t, t.transpose() * &k * &t);
    let li = mr.cholesky().unwrap().l().try_inverse().unwrap();
    let a = &li * &kr * li.transpose();
    let mut f: Vec<f64> = SymmetricEigen::new((&a + a.transpose()) * 0.5).eigenvalues.iter().map(|x| x.max(0.0).sqrt() / (2.0 * PI)).collect();
    f.sort_by(|x, y| x.partial_cmp(y).unwrap());
    f[6..].to_vec()
}

#[test]
fn flywheel_on_the_seat_numbers_behind_the_modelling_decision() {
    // model.rs docs: with the Table 5.2 flywheel (85.23 kg, Ixx 1.32959, Izz 2.454628 kg m^2)
    // on the seat node, the full beam model's lowest bending pair is the flywheel nodding
    // (217, 230 Hz) with the shaft modes at 545, 551 Hz; the two free-free shaft modes as a
    // Ritz basis give 248, 282 Hz for the nodding (Rayleigh-Ritz: upper bounds). The
    // numbers are regression pins of flexbody's output (0.5 %, the printed rounding of
    // the README's 217/230 Hz); the property they illustrate, the Ritz values bound
    // the full model's from above, is asserted independently of them below.
    let (part, modes) = crank();
    let mut with_fly = part.clone();
    let seat = node(&part, "flywheel");
    with_fly.model.add_point_mass(seat, 85.23, nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.32959, 1.32959, 2.454628)));
    let full = with_fly.free_modes().unwrap().frequencies_hz();
    let ritz = ritz_hz(&with_fly, &[modes.shapes.column(6), modes.shapes.column(7)]);
    let near = |x: f64, y: f64| (x / y - 1.0).abs() < 5e-3;
    assert!(near(full[6], 217.0) && near(full[7], 230.0) && near(full[8], 545.0) && near(full[9], 551.0), "{:?}", &full[6..10]);
    assert!(near(ritz[0], 248.0) && near(ritz[1], 282.0), "{ritz:?}");
    assert!(ritz[0] >= full[6] && ritz[1] >= full[7]);
    eprintln!("shaft + flywheel: full {:?} Hz, 2-mode Ritz {ritz:?} Hz", &full[6..10]);
}

/// Amplitude spectrum (Hann window) of a uniformly sampled signal: `(frequency Hz, amplitude)`.
fn spectrum(x: &[f64], dt: f64) -> Vec<(f64, f64)> {
    use rustfft::{num_complex::Complex, FftPlanner};
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<Complex<f64>> =
        x.iter().enumerate().map(|(k, &v)| Complex::new((v - mean) * (0.5 - 0.5 * (2.0 * PI * k as f64 / n as f64).cos()), 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    (0..n / 2).map(|k| (k as f64 / (n as f64 * dt), 4.0 * buf[k].norm() / n as f64)).collect()
}

#[test]
fn firing_run_shows_the_bending_resonance_in_the_piston_acceleration() {
    // the assembled flexible crank train at 1800 rpm: FE crankshaft properties with the
    // E6 flywheel, rod and piston (ideal guide), journals on 2e9 N/m film-like springs,
    // a combustion-like gas-force pulse (30 kN Gaussian, 20 deg wide, 10 deg after TDC)
    // every 720 deg, four cycles. Expected resonance: the Ritz eigen-analysis at TDC on
    // these supports (independent, above) shifted by the Coriolis split of the spinning
    // frame (rotating_frame, mode 1: 415.7 / 420.5); the rod and piston's share of the
    // pin mass varies around the cycle, hence a 3 % band. That is the frequency of the
    // body-frame coordinate crank_bending_1; global quantities such as piston_a see the
    // body-frame vibration modulated by the rotation (sidebands at +- 30 Hz; the upper
    // one dominates here). The rigid model has no such resonance: its 300-700 Hz
    // piston acceleration must be far smaller.
    let omega = 1800.0 * PI / 30.0;
    let run = |flexible: bool| {
        let mut p = crank_only();
        p.flywheel_mass = 85.23;
        p.flywheel_inertia = [1.32959, 1.32959, 2.454628];
        p.conrod_mass = 2.01;
        p.conrod_inertia = e6_data::inertia::CONROD_IZZ_COM;
        p.conrod_com_from_big_end = e6_data::inertia::CONROD_COM_FROM_BIG_END;
        p.piston_mass = 0.45;
        p.piston_inertia = 0.000462;
        p.support_stiffness = 2e9;
        p.support_damping = 2e4;
        p.speed_initial = omega;
        p.flexible = flexible;
        let tol = Tolerances { rtol: 1e-7, atol_q: 1e-12, atol_v: 1e-8, max_steps: 100_000 };
        let mut ct = CrankTrain::new(p.clone(), tol).unwrap();
        let dt = 0.2f64.to_radians() / omega;
        let steps = 4 * 3600;
        let gas = |th: f64| {
            let d = (th.rem_euclid(4.0 * PI) - 10f64.to_radians()) / 20f64.to_radians();
            (30e3 * (-d * d).exp(), -2.0 * d / 20f64.to_radians() * 30e3 * (-d * d).exp())
        };
        let (mut acc, mut b1) = (Vec::with_capacity(steps), Vec::with_capacity(steps));
        for _ in 0..steps {
            let (f, dfdth) = gas(ct.q[TH]);
            let mut path = LoadPath::default();
            path.value[0] = f;
            path.derivatives[0][0] = dfdth * ct.v[TH];
            ct.step(dt, &path).unwrap();
            let (f1, _) = gas(ct.q[TH]);
            let loads = crank_train::physics::model::Loads { f_gas: f1, ..Default::default() };
            let o = ct.outputs_with(&loads, &Default::default()).unwrap();
            acc.push(o.piston_a);
            b1.push(o.crank_bending[0]);
        }
        (spectrum(&acc, dt), spectrum(&b1, dt), p)
    };
    let band = |sp: &[(f64, f64)]| sp.iter().filter(|(f, _)| *f > 300.0 && *f < 700.0).fold((0.0, 0.0), |m: (f64, f64), &(f, a)| if a > m.1 { (f, a) } else { m });
    let (flex, flex_b1, p) = run(true);
    let (rigid, _, _) = run(false);
    let (f_peak, _) = band(&flex_b1);
    let (f_acc, a_flex) = band(&flex);
    let (_, a_rigid) = band(&rigid);
    let (w2, vecs) = ritz(p.support_stiffness, &p);
    let j = (0..6).max_by(|&a, &b| vecs[(4, a)].abs().partial_cmp(&vecs[(4, b)].abs()).unwrap()).unwrap();
    let f_ritz = w2[j].sqrt() / (2.0 * PI);
    let (f_rot, _) = rotating_frame(omega, 0.0);
    let expected = f_ritz * f_rot[0] / CRANK_BENDING_MODES[0].frequency_hz;
    eprintln!("firing run: crank_bending_1 peak {f_peak:.2} Hz; piston_a peak {f_acc:.2} Hz ({a_flex:.3} m/s2), rigid 300-700 Hz max {a_rigid:.4} m/s2; Ritz at TDC {f_ritz:.1} Hz, with the spin {expected:.1} Hz");
    assert!((f_peak / expected - 1.0).abs() < 0.03, "peak {f_peak} Hz vs {expected} Hz");
    assert!(a_flex > 30.0 * a_rigid, "flexible {a_flex} vs rigid {a_rigid}");
}
