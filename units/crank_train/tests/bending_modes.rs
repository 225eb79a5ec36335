//! The crankshaft bending modes of the flexible crank train (issue 8) against
//! flexbody, the independent finite-element source: the mode constants, the
//! free-free ringing, and the crank on stiff journal supports carrying the rod and
//! piston against a Ritz eigen-analysis assembled here from flexbody's FE matrices.

use crank_train::physics::integrator::Tolerances;
use crank_train::physics::model::{LoadPath, Params, B1, B2, CRANK_BENDING_MODES, TH, X0, Y0, AX, AY};
use crank_train::physics::sim::CrankTrain;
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
    p.flywheel_inertia = [0.0, 0.0, 2.454628];
    p.conrod_mass = 0.0;
    p.conrod_inertia = 0.0;
    p.piston_mass = 0.0;
    p.piston_inertia = 0.0;
    p.ideal_piston_guide = true;
    p.gravity = 0.0;
    p.speed_initial = 0.0;
    p.flexible = true;
    p
}

fn tol() -> Tolerances {
    Tolerances { rtol: 1e-9, atol_q: 1e-15, atol_v: 1e-11, max_steps: 100_000 }
}

/// Upward zero crossings (linear interpolation) of a sampled signal -> mean frequency.
fn crossing_frequency(t: &[f64], x: &[f64]) -> f64 {
    let mut ups = Vec::new();
    for k in 1..x.len() {
        if x[k - 1] < 0.0 && x[k] >= 0.0 {
            ups.push(t[k - 1] + (t[k] - t[k - 1]) * x[k - 1] / (x[k - 1] - x[k]));
        }
    }
    assert!(ups.len() > 10, "{} crossings", ups.len());
    (ups.len() - 1) as f64 / (ups[ups.len() - 1] - ups[0])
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
        assert!((f_sim / fd - 1.0).abs() < 2e-4, "mode {i}: crank train {f_sim} Hz vs flexbody {fd} Hz");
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
    for d in 0..2 {
        let row = t.row(6 * n + d);
        mr += pin_mass[d] * row.transpose() * row;
    }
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
    p.conrod_inertia = 0.045745;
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
        assert!((f / expect_hz[i] - 1.0).abs() < 2e-4, "mode {i}: crank train {f} Hz vs Ritz {} Hz", expect_hz[i]);
        // single-mode motion: no beating, the amplitude stays 1e-5 m to the end
        let late = b[i][b[i].len() - 300..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!((late / 1e-5 - 1.0).abs() < 2e-3, "mode {i}: late amplitude {late:e}");
        // the supports and the rod/piston shift the frequency well away from free-free
        let ff = CRANK_BENDING_MODES[i].frequency_hz;
        assert!((f / ff - 1.0).abs() > 0.01, "mode {i}: {f} Hz vs free-free {ff} Hz");
        eprintln!("supported mode {}: crank train {f:.4} Hz, Ritz {:.4} Hz, free-free {ff:.4} Hz, late amplitude {late:e} m", i + 1, expect_hz[i]);
    }
}
