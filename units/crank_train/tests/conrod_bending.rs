//! The connecting rod's swing-plane bending mode of the flexible crank train
//! against flexbody, the independent finite-element source: the mode constants, the
//! rod pinned between a fixed crank pin and the guided piston against an eigen-analysis
//! assembled here from flexbody's FE matrices, and the bit-identity of the flexible model
//! with `conrod_bending = false`.

use crank_train::physics::integrator::Tolerances;
use crank_train::physics::model::{LoadPath, Params, CONROD_BENDING_MODE, RB};
use crank_train::physics::sim::CrankTrain;
use common::crossing_frequency;

mod common;
use flexbody::e6::{self, classify, ModeKind, Part, FREE_FREE_RIGID_MODES};
use flexbody::eigen::{generalized_eigen, select, Modes};
use flexbody::fe::{rigid_modes, rigid_properties, MassKind};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

fn rod() -> (Part, Modes) {
    let part = e6::conrod(&e6::ConrodDims::default()).unwrap();
    let modes = part.free_modes().unwrap();
    (part, modes)
}

fn node(part: &Part, name: &str) -> usize {
    part.interface.iter().find(|(n, _)| n == name).unwrap().1
}

/// flexbody mode index of the first swing-plane (X) bending mode: the second elastic
/// mode (the first, 577 Hz, bends out of the swing plane).
const SWING_MODE: usize = FREE_FREE_RIGID_MODES + 1;

/// Shank node nearest mid-span and its chord-relative deflection in mode `j`.
fn sag(part: &Part, modes: &Modes, j: usize) -> (usize, f64) {
    let (be, se) = (node(part, "big_end"), node(part, "small_end"));
    let l = part.model.nodes[se].y;
    let mid = (0..part.model.nodes.len())
        .min_by(|&a, &b| (part.model.nodes[a].y - l / 2.0).abs().partial_cmp(&(part.model.nodes[b].y - l / 2.0).abs()).unwrap())
        .unwrap();
    let phi = modes.shapes.column(j);
    let y = part.model.nodes[mid].y;
    (mid, phi[6 * mid] - (phi[6 * be] + y / l * (phi[6 * se] - phi[6 * be])))
}

#[test]
fn mode_constant_is_flexbodys_first_swing_plane_mode() {
    // expected: flexbody::e6's conrod, free-free consistent-mass modes; the first elastic
    // mode is the tuned 577 Hz one (thesis FE 569 Hz) bending along Z (out of the swing
    // plane: its end centres do not move in X-Y, so planar pin forces do no work on it);
    // the second, 1086.7 Hz, bends in the swing plane (X) and is the crank train's RB
    let (part, modes) = rod();
    let (be, se) = (node(&part, "big_end"), node(&part, "small_end"));
    let first = FREE_FREE_RIGID_MODES;
    assert_eq!(classify(&modes, first, &part.axis_nodes, 1, 0.02), ModeKind::BendingZ);
    assert!((modes.frequency_hz(first) / 569.0 - 1.0).abs() < 0.05, "{}", modes.frequency_hz(first));
    let phi0 = modes.shapes.column(first);
    for n in [be, se] {
        for d in [0, 1] {
            assert!(phi0[6 * n + d].abs() < 1e-12, "out-of-plane mode moves an end centre in-plane: {:e}", phi0[6 * n + d]);
        }
    }
    assert_eq!(classify(&modes, SWING_MODE, &part.axis_nodes, 1, 0.02), ModeKind::BendingX);
    let c = &CONROD_BENDING_MODE;
    let (mid, s) = sag(&part, &modes, SWING_MODE);
    assert!((modes.frequency_hz(SWING_MODE) / c.frequency_hz - 1.0).abs() < 1e-9, "{} Hz", modes.frequency_hz(SWING_MODE));
    assert!((1.0 / (s * s) / c.modal_mass - 1.0).abs() < 1e-9, "modal mass {}", 1.0 / (s * s));
    assert!((part.model.nodes[mid].y - c.scaling_node_y).abs() < 1e-12);
    let phi = modes.shapes.column(SWING_MODE);
    for (n, shape) in [(be, c.big_end), (se, c.small_end)] {
        for d in 0..2 {
            assert!((phi[6 * n + d] / s - shape[d]).abs() < 1e-9, "node {n}[{d}]: {:e} vs {:e}", phi[6 * n + d] / s, shape[d]);
        }
        // no out-of-plane component at the ends
        assert!(phi[6 * n + 2].abs() < 1e-12);
    }
    // mean-axis frame: the mode is M-orthogonal to the rigid-body modes, R^T M phi = 0
    let (_, m) = part.model.assemble(MassKind::Consistent).unwrap();
    let r = rigid_modes(&part.model.nodes);
    let coupling = r.transpose() * &m * phi;
    assert!(coupling.amax() < 1e-9, "rigid-elastic coupling {coupling}");
}

/// The crank train with the FE rod's rigid properties, crank held at TDC at rest on very
/// stiff journal springs (1e12 N/m: the rod mode needs floating bearings; the crank pin's
/// compliance is 1e-5 of the rod's modal stiffness), crankshaft bending off, the piston
/// on the ideal guide, gravity off: the rod pinned at the crank pin, its small end sliding
/// along the cylinder axis.
fn pinned_rod(zeta: f64) -> Params {
    let (part, _) = rod();
    let (_, m) = part.model.assemble(MassKind::Consistent).unwrap();
    let r = rigid_modes(&part.model.nodes);
    let (mass, com, _, jc) = rigid_properties(&(r.transpose() * &m * &r));
    let mut p = Params::e6();
    p.conrod_mass = mass;
    p.conrod_com_from_big_end = com.y;
    p.conrod_inertia = jc[(2, 2)];
    p.flexible = true;
    p.crank_bending = false;
    p.support_stiffness = 1e12;
    p.ideal_piston_guide = true;
    p.prescribed_speed = true;
    p.speed_initial = 0.0;
    p.gravity = 0.0;
    p.conrod_damping_ratio = zeta;
    p
}

/// Ritz vector of the pinned rod from flexbody's FE model: the free-free swing mode plus
/// the rigid motion (X, Y translation, rotation about Z; solved here from the FE rigid
/// modes) that holds the big-end centre and the small end's X, returned with the FE
/// matrices. Its Rayleigh quotient is the one-mode frequency of the pinned rod.
fn ritz_vector() -> (DVector<f64>, DMatrix<f64>, DMatrix<f64>, Part) {
    let (part, modes) = rod();
    let (k, m) = part.model.assemble(MassKind::Consistent).unwrap();
    let r = rigid_modes(&part.model.nodes);
    let (be, se) = (node(&part, "big_end"), node(&part, "small_end"));
    let dofs = [6 * be, 6 * be + 1, 6 * se];
    let cols = [0usize, 1, 5];
    let phi = modes.shapes.column(SWING_MODE).into_owned();
    let a = DMatrix::from_fn(3, 3, |i, j| r[(dofs[i], cols[j])]);
    let b = DVector::from_fn(3, |i, _| -phi[dofs[i]]);
    let x = a.lu().solve(&b).unwrap();
    let mut v = phi;
    for (j, &c) in cols.iter().enumerate() {
        v += x[j] * r.column(c);
    }
    for &d in &dofs {
        assert!(v[d].abs() < 1e-12);
    }
    (v, k, m, part)
}

#[test]
fn pinned_rod_rings_at_the_fe_frequency_of_its_one_mode_basis_with_modal_damping() {
    // expected: the Rayleigh quotient w^2 = v^T K v / v^T M v of the Ritz vector above
    // (flexbody's FE matrices, independent of the crank train's map), and the decay rate
    // sigma = zeta w_c / (v^T M v) of the modal damping 2 zeta w_c (mass-normalised
    // mode); the crank train's ringing is f_d = sqrt(w^2 - sigma^2) / 2 pi
    let (v, k, m, part) = ritz_vector();
    let (vmv, vkv) = ((v.transpose() * &m * &v)[(0, 0)], (v.transpose() * &k * &v)[(0, 0)]);
    let w2 = vkv / vmv;
    let zeta = 0.01;
    let wc = 2.0 * PI * CONROD_BENDING_MODE.frequency_hz;
    let sigma = zeta * wc / vmv;
    let fd = (w2 - sigma * sigma).sqrt() / (2.0 * PI);
    // the full FE model with the same supports (in-plane dofs, big-end X/Y and small-end X
    // held, the 0.45 kg piston on the small end's Y): Rayleigh-Ritz bounds it from above
    let (be, se) = (node(&part, "big_end"), node(&part, "small_end"));
    let n = part.model.nodes.len();
    let keep: Vec<usize> = (0..n).flat_map(|i| [6 * i, 6 * i + 1, 6 * i + 5]).filter(|d| ![6 * be, 6 * be + 1, 6 * se].contains(d)).collect();
    let (kk, mut mm) = (select(&k, &keep, &keep), select(&m, &keep, &keep));
    let piston = keep.iter().position(|&d| d == 6 * se + 1).unwrap();
    mm[(piston, piston)] += 0.45;
    let full = generalized_eigen(&kk, &mm).unwrap().frequency_hz(0);
    let f_ritz = w2.sqrt() / (2.0 * PI);
    assert!(f_ritz >= full && f_ritz < 1.05 * full, "Ritz {f_ritz} Hz vs full pinned FE {full} Hz");

    let mut ct = CrankTrain::new(pinned_rod(zeta), Tolerances { rtol: 1e-9, atol_q: 1e-15, atol_v: 1e-11, max_steps: 100_000 }).unwrap();
    ct.q[RB] = 1e-5;
    let h = 1e-5;
    let (mut t, mut c) = (Vec::new(), Vec::new());
    for i in 1..=4000 {
        ct.step(h, &LoadPath::default()).unwrap();
        t.push(i as f64 * h);
        c.push(ct.q[RB]);
    }
    let f_sim = crossing_frequency(&t, &c);
    assert!((f_sim / fd - 1.0).abs() < 2e-4, "crank train {f_sim} Hz vs FE Ritz {fd} Hz");
    // envelope over 20 periods (window maxima one period wide, same phase)
    let pd = 1.0 / fd;
    let amp = |a: f64| t.iter().zip(&c).filter(|(tt, _)| **tt >= a && **tt < a + pd).fold(0.0f64, |mx, (_, x)| mx.max(x.abs()));
    let ratio = amp(20.0 * pd) / amp(0.0);
    let expected = (-sigma * 20.0 * pd).exp();
    assert!((ratio / expected - 1.0).abs() < 5e-3, "decay {ratio} vs {expected}");
    // the support lowers the frequency from free-free (the rod frame must move with the mode)
    assert!(f_sim < 0.9 * CONROD_BENDING_MODE.frequency_hz);
    // README ("Flexible bodies"): "it rings at 966.2 Hz, 0.06 % above the full FE model
    // with the same supports". Regression pins at the printed rounding (0.05 Hz,
    // 0.005 %); the independent checks are the two above (crank train against the FE
    // Ritz frequency to 2e-4, Ritz above the full FE model: Rayleigh-Ritz bound).
    assert!((f_sim - 966.2).abs() <= 0.05, "README: 966.2 Hz, the crank train rings at {f_sim} Hz");
    assert!((100.0 * (f_sim / full - 1.0) - 0.06).abs() <= 0.005, "README: 0.06 % above the full FE model, {} %", 100.0 * (f_sim / full - 1.0));
    eprintln!(
        "pinned rod: crank train {f_sim:.4} Hz, FE Ritz {fd:.4} Hz (undamped {f_ritz:.4}), full pinned FE {full:.4} Hz, free-free {:.4} Hz, decay {ratio:.5} vs {expected:.5}",
        CONROD_BENDING_MODE.frequency_hz
    );
}

/// 300 macro steps of 0.1 deg at 1800 rpm with E6-like held loads and a gas-force ramp
/// (the run of tests/rigid_snapshot.rs), flexible floating crank on film-like springs.
fn flexible_run(conrod_bending: bool) -> ([u64; 10], [u64; 10], u32, CrankTrain) {
    let mut p = Params::e6();
    p.support_stiffness = 2e9;
    p.support_damping = 1.2e7;
    p.guide_stiffness = 1e7;
    p.guide_damping = 2e4;
    p.flexible = true;
    p.conrod_bending = conrod_bending;
    let (q, v, evals, ct) = common::snapshot_run(p);
    (q[..10].try_into().unwrap(), v[..10].try_into().unwrap(), evals, ct)
}

#[test]
fn flexible_run_without_the_rod_mode_matches_its_pinned_bits() {
    // expected bits of the flexible model with conrod_bending = false (N = 10, crank
    // torsion + two bending modes), release profile, E6 defaults. Re-pinned when each macro
    // step began with the step size suggested after the previous one's first internal
    // step instead of its last (integrator.rs): 2081 -> 1667 evaluations, fewer rejected
    // first attempts; the state moved within the integrator's tolerance.
    let (q, v, evals, ct) = flexible_run(false);
    let q_rec = [
        0x3fe0c66236d3f1db, 0x3eb4fb21f02ff9a7, 0x3eb22576cd0ef4e3, 0xbe8fe7bc1f412945, 0x3eb16e8245c39d3f, 0x3ef1562a7714d7c2, 0xbf3482a9844046b1, 0xbf3f4e84e5033343,
        0xbec980022b4845af, 0xbef25c358e8d5bb7,
    ];
    let v_rec = [
        0x406798e61c0515cb, 0x3f5798851a9eed09, 0x3f65fbbb00215b65, 0xbf83ea031e78bc70, 0xbf63180b94f42014, 0x3f8db5176c99d488, 0xbfcb4c865d5c66f7, 0xbfbd02603303f0d8,
        0xbf96a935f4f61a79, 0xbf9df5f7d6459bc3,
    ];
    assert_eq!(q, q_rec);
    assert_eq!(v, v_rec);
    assert_eq!(evals, 1667);
    assert_eq!((ct.q[RB], ct.v[RB]), (0.0, 0.0));
    // and with the rod mode on, the same run bends the rod (its whipping in the swing
    // plane loads the mode through the pins) by micrometres, far below the crank throw
    let (_, _, evals_rod, ct) = flexible_run(true);
    assert!(ct.q[RB].abs() > 1e-8 && ct.q[RB].abs() < 1e-4, "rod deflection {:e} m", ct.q[RB]);
    eprintln!("flexible run with the rod mode: conrod deflection {:e} m, {evals_rod} evaluations (without: {evals})", ct.q[RB]);
}

#[test]
fn rod_whipping_at_constant_speed_matches_the_quasi_static_virtual_work_of_the_pin_forces() {
    // expected (independent of the crank train's Lagrangian map): the rigid slider crank at
    // constant speed (closed-form positions, accelerations by central differences), the
    // rigid rod's Newton-Euler with the piston's axial inertia gives the pin forces on the
    // rod F_B (crank pin) and F_P (piston pin); in the mean-axis frame the mode's load is
    // their virtual work on the end deflections, Q_c = F_B . R(phi) u_B + F_P . R(phi) u_P,
    // and well below resonance (30 Hz against 966 Hz: the dynamic amplification of the
    // first harmonics is (f / f_n)^2 < 0.5 %) c = Q_c / k_c. Crank on 1e12 N/m journal
    // springs, crankshaft bending off, ideal piston guide, gravity off, no gas;
    // conrod_damping_ratio 5 % so the start transient is gone after one revolution
    // (decay rate ~270 1/s: e^-9).
    let mut p = Params::e6();
    p.flexible = true;
    p.crank_bending = false;
    p.support_stiffness = 1e12;
    p.ideal_piston_guide = true;
    p.prescribed_speed = true;
    p.gravity = 0.0;
    p.conrod_damping_ratio = 0.05;
    let w = p.speed_initial;
    let (r, l, a, m, i_rod, mp) = (p.crank_radius, p.conrod_length, p.conrod_com_from_big_end, p.conrod_mass, p.conrod_inertia, p.piston_mass);
    let mode = &CONROD_BENDING_MODE;
    let kc = mode.modal_mass * (2.0 * PI * mode.frequency_hz).powi(2);
    // rigid slider crank (delta = 0): B = (-r sin th, r cos th), P = (0, y_B + sqrt(L^2 - x_B^2))
    let pose = |th: f64| {
        let b = [-r * th.sin(), r * th.cos()];
        let py = b[1] + (l * l - b[0] * b[0]).sqrt();
        let phi = b[0].atan2(py - b[1]);
        let com = [b[0] + a / l * (0.0 - b[0]), b[1] + a / l * (py - b[1])];
        (b, py, phi, com)
    };
    let quasi_static = |th: f64| {
        let d = 1e-4;
        let (b, py, phi, com) = pose(th);
        let (_, pyp, phip, comp) = pose(th + d);
        let (_, pym, phim, comm) = pose(th - d);
        let acc = |x: f64, xp: f64, xm: f64| (xp - 2.0 * x + xm) / (d * d) * w * w;
        let a_c = [acc(com[0], comp[0], comm[0]), acc(com[1], comp[1], comm[1])];
        let (phi_dd, a_p) = (acc(phi, phip, phim), acc(py, pyp, pym));
        // forces on the rod: F_P y from the piston (massless guide reaction is along X),
        // then F_B + F_P = m a_c and (B - c) x F_B + (P - c) x F_P = I phi''
        let fpy = -mp * a_p;
        let (rb, rp) = ([b[0] - com[0], b[1] - com[1]], [0.0 - com[0], py - com[1]]);
        // F_B = m a_c - F_P; moment: rb x (m a_c - F_P) + rp x F_P = I phi'' -> solve F_Px
        let cross = |u: [f64; 2], v: [f64; 2]| u[0] * v[1] - u[1] * v[0];
        let base = cross(rb, [m * a_c[0], m * a_c[1] - fpy]) + cross(rp, [0.0, fpy]);
        // d/dF_Px of the moment: rb x (-1, 0) + rp x (1, 0) = rb[1] - rp[1]
        let fpx = (i_rod * phi_dd - base) / (rb[1] - rp[1]);
        let fp = [fpx, fpy];
        let fb = [m * a_c[0] - fpx, m * a_c[1] - fpy];
        let e = [phi.cos(), phi.sin()];
        (fb[0] * e[0] + fb[1] * e[1]) * mode.big_end[0] / kc + (fp[0] * e[0] + fp[1] * e[1]) * mode.small_end[0] / kc
    };
    let mut ct = CrankTrain::new(p, Tolerances { rtol: 1e-7, atol_q: 1e-13, atol_v: 1e-9, max_steps: 100_000 }).unwrap();
    let h = 2f64.to_radians() / w;
    for _ in 0..180 {
        ct.step(h, &LoadPath::default()).unwrap();
    }
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for _ in 0..180 {
        ct.step(h, &LoadPath::default()).unwrap();
        let c_qs = quasi_static(ct.q[crank_train::physics::model::TH]);
        worst = worst.max((ct.q[RB] - c_qs).abs());
        peak = peak.max(c_qs.abs());
    }
    assert!(peak > 1e-7, "the rod must bend: {peak:e} m");
    // README: "at 1800 rpm it whips by about 15 um": regression pin of the quasi-static
    // peak at the printed rounding (0.5 um); the crank train's agreement with it (below)
    // is the independent check
    assert!((peak - 15e-6).abs() <= 0.5e-6, "README: about 15 um, quasi-static peak {peak:e} m");
    assert!(worst < 0.02 * peak, "crank train vs quasi-static virtual work: {worst:e} m of {peak:e} m");
    eprintln!("rod whipping at {:.0} rpm: quasi-static peak {peak:e} m, worst difference {worst:e} m ({:.3} %)", w * 30.0 / PI, 100.0 * worst / peak);
}
