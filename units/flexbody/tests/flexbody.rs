//! System tests of the flexbody crate: closed-form beam frequencies, Craig-Bampton
//! accuracy and exactness, the tuned E6 parts, energy conservation, the torsional
//! frequency response and the Matrix Market import.

use std::path::Path;

use flexbody::cms::{craig_bampton, ModeSelection};
use flexbody::e6::{self, classify, ModeKind};
use flexbody::eigen::{complement, generalized_eigen, select, spd_solve};
use flexbody::fe::{BeamModel, MassKind, Material, Section};
use flexbody::modal::{ModalBasis, ModalBody, DEFAULT_DAMPING_RATIO};
use flexbody::mtx;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

const PI: f64 = std::f64::consts::PI;

/// Slender steel beam along X, 1 m, 20 x 40 mm (bending in X-Y uses the 20 mm side),
/// Euler-Bernoulli elements (no shear, no rotary inertia) to match the closed forms.
fn slender_beam(n: usize) -> BeamModel {
    let mut m = BeamModel::new();
    let a = m.add_node(0.0, 0.0, 0.0);
    let b = m.add_node(1.0, 0.0, 0.0);
    m.add_member(
        a,
        b,
        n,
        Section::rectangle(0.02, 0.04),
        Material::E6_STEEL,
        Vector3::y(),
        false,
    );
    m
}

/// `(beta_n L)^2 sqrt(E I / (rho A L^4)) / (2 pi)` for bending in X-Y (I = b h^3/12, h = 20 mm).
fn eb_hz(beta_l: f64) -> f64 {
    let s = Section::rectangle(0.02, 0.04);
    let mat = Material::E6_STEEL;
    beta_l * beta_l * (mat.youngs_modulus * s.iz / (mat.density * s.area)).sqrt() / (2.0 * PI)
}

fn bending_y_hz(k: &DMatrix<f64>, m: &DMatrix<f64>, axis_nodes: &[usize], skip: usize) -> Vec<f64> {
    let modes = generalized_eigen(k, m).unwrap();
    (skip..modes.lambda.len())
        .filter(|&j| classify(&modes, j, axis_nodes, 0, 0.01) == ModeKind::BendingY)
        .map(|j| modes.frequency_hz(j))
        .collect()
}

#[test]
fn cantilever_first_three_frequencies_within_one_percent() {
    // Blevins, Formulas for Natural Frequency and Mode Shape (1979), Table 8-1,
    // clamped-free: beta_n L = 1.87510, 4.69409, 7.85476.
    let model = slender_beam(20);
    let (k, m) = model.assemble(MassKind::ConsistentNoRotary).unwrap();
    let free = complement(model.ndof(), &[0, 1, 2, 3, 4, 5]);
    let (kf, mf) = (select(&k, &free, &free), select(&m, &free, &free));
    // axis nodes in the reduced numbering: node n -> n - 1
    let axis: Vec<usize> = (0..model.nodes.len() - 1).collect();
    let f = bending_y_hz(&kf, &mf, &axis, 0);
    for (i, bl) in [1.87510, 4.69409, 7.85476].iter().enumerate() {
        let exact = eb_hz(*bl);
        assert!(
            (f[i] / exact - 1.0).abs() < 0.01,
            "mode {i}: {} vs {exact}",
            f[i]
        );
    }
}

#[test]
fn free_free_first_three_frequencies_within_one_percent() {
    // Blevins (1979), Table 8-1, free-free: beta_n L = 4.73004, 7.85320, 10.9956.
    let model = slender_beam(20);
    let (k, m) = model.assemble(MassKind::ConsistentNoRotary).unwrap();
    let axis: Vec<usize> = (0..model.nodes.len()).collect();
    let f = bending_y_hz(&k, &m, &axis, 6);
    for (i, bl) in [4.73004, 7.85320, 10.9956].iter().enumerate() {
        let exact = eb_hz(*bl);
        assert!(
            (f[i] / exact - 1.0).abs() < 0.01,
            "mode {i}: {} vs {exact}",
            f[i]
        );
    }
    // The lumped-mass variant converges to the same value from below (O(h^2)): within 2 %
    // on 20 elements.
    let (k, ml) = model.assemble(MassKind::Lumped).unwrap();
    let fl = bending_y_hz(&k, &ml, &axis, 6);
    assert!(
        (fl[0] / eb_hz(4.73004) - 1.0).abs() < 0.02,
        "lumped {}",
        fl[0]
    );
}

#[test]
fn timoshenko_shear_lowers_a_stubby_beam() {
    // Shear flexibility and rotary inertia lower the frequency of a stubby beam (L/h = 5).
    // First-order Timoshenko correction (Han, Benaroya & Wei, JSV 225, 1999):
    // f_T / f_EB ~ 1 - (beta L)^2 (h/L)^2 (1 + E/(kappa G)) / 24 = 0.85 with beta L = 4.73,
    // which overstates the drop at this slenderness; we check 0.85 < ratio < 0.97.
    let mut m = BeamModel::new();
    let a = m.add_node(0.0, 0.0, 0.0);
    let b = m.add_node(0.1, 0.0, 0.0);
    let chain = m.add_member(
        a,
        b,
        20,
        Section::rectangle(0.02, 0.04),
        Material::E6_STEEL,
        Vector3::y(),
        true,
    );
    let (k, mm) = m.assemble(MassKind::Consistent).unwrap();
    let ft = bending_y_hz(&k, &mm, &chain, 6)[0];
    let mut m2 = m.clone();
    for e in &mut m2.elements {
        e.shear = false;
    }
    let (k2, mm2) = m2.assemble(MassKind::ConsistentNoRotary).unwrap();
    let fe = bending_y_hz(&k2, &mm2, &chain, 6)[0];
    let r = ft / fe;
    assert!(r > 0.85 && r < 0.97, "ratio {r}");
}

fn crank_reduced(
    f_interest: f64,
) -> (e6::Part, DMatrix<f64>, DMatrix<f64>, flexbody::CraigBampton) {
    let part = e6::crankshaft(&e6::CrankshaftDims::default()).unwrap();
    let (k, m) = part.model.assemble(MassKind::Consistent).unwrap();
    let cb = craig_bampton(
        &k,
        &m,
        &part.boundary_dofs(),
        ModeSelection::ThesisRule {
            highest_frequency_of_interest_hz: f_interest,
        },
    )
    .unwrap();
    (part, k, m, cb)
}

#[test]
fn reduction_reproduces_full_frequencies_below_cutoff() {
    // Reference: the unreduced model's free-free eigenvalues (same K, M). Band checked:
    // up to 1000 Hz (the thesis's frequency area, sec. 3.3.5). With the thesis rule
    // (modes to 2000 Hz) the crank's third mode is 5.6 % stiff (with four clamped
    // interface nodes the fixed-interface modes start high), so for 0.5 % the
    // fixed-interface modes are kept to 4x the band.
    let f_int = 1000.0;
    let (_, k, m, cb) = crank_reduced(2.0 * f_int);

    assert!(
        cb.n_modal() > 0 && cb.n_modal() < k.nrows() / 4,
        "kept {} modes",
        cb.n_modal()
    );
    let full = generalized_eigen(&k, &m).unwrap();
    let red = generalized_eigen(&cb.stiffness, &cb.mass).unwrap();
    let mut checked = 0;
    for j in 6..full.lambda.len() {
        let ff = full.frequency_hz(j);
        if ff > f_int {
            break;
        }
        let fr = red.frequency_hz(j);
        assert!(
            (fr / ff - 1.0).abs() < 0.005,
            "mode {j}: reduced {fr} vs full {ff}"
        );
        // Rayleigh-Ritz: the reduced model is never softer than the full one.
        assert!(
            fr >= ff * (1.0 - 1e-7),
            "mode {j}: reduced {fr} below full {ff}"
        );
        checked += 1;
    }
    assert!(checked >= 3);
}

#[test]
fn static_interface_response_is_exact() {
    // Constraint modes are the exact static response to interface displacements, so a
    // statically loaded component (held at main_front) must deflect identically at the
    // interface (and everywhere) in the full and the reduced model.
    let (part, k, _, cb) = crank_reduced(1000.0);
    let held_full: Vec<usize> = (0..6).map(|d| 6 * part.interface[0].1 + d).collect();
    let free_full = complement(k.nrows(), &held_full);
    let kf = select(&k, &free_full, &free_full);
    let nr = cb.stiffness.nrows();
    let free_red: Vec<usize> = (6..nr).collect();
    let kr = select(&cb.stiffness, &free_red, &free_red);
    for (bi, &dof) in cb.boundary_dofs.iter().enumerate().skip(6) {
        let mut f_full = DMatrix::zeros(free_full.len(), 1);
        f_full[(free_full.iter().position(|&x| x == dof).unwrap(), 0)] = 1.0;
        let u_full = spd_solve(&kf, &f_full, "full").unwrap();
        let mut f_red = DMatrix::zeros(free_red.len(), 1);
        f_red[(bi - 6, 0)] = 1.0;
        let q = spd_solve(&kr, &f_red, "reduced").unwrap();
        let mut qf = DVector::zeros(nr);
        for (i, &c) in free_red.iter().enumerate() {
            qf[c] = q[(i, 0)];
        }
        let u_red = cb.expand(&qf);
        let scale = u_full.amax();
        for (i, &d) in free_full.iter().enumerate() {
            assert!(
                (u_full[(i, 0)] - u_red[d]).abs() <= 1e-8 * scale,
                "load at dof {dof}: dof {d} full {} reduced {}",
                u_full[(i, 0)],
                u_red[d]
            );
        }
    }
}

#[test]
fn e6_modes_within_five_percent() {
    // Thesis Table 6.3 FE column (free-free, see e6 module docs): 415, 513, 569, 1345 Hz.
    let f = e6::e6_tuned_frequencies().unwrap();
    let targets = [
        e6::THESIS_CRANK_INPLANE_BENDING.0,
        e6::THESIS_CRANK_TORSION.0,
        e6::THESIS_CONROD_BENDING.0,
        e6::THESIS_FLYWHEEL_FIRST.0,
    ];
    for (x, t) in f.iter().zip(targets) {
        assert!(
            (x / t - 1.0).abs() < 0.05,
            "{x} Hz vs thesis {t} Hz (all: {f:?})"
        );
    }
}

#[test]
fn e6_mass_properties() {
    // Flywheel and conrod are built to hit Table 5.2 exactly (mass, Izz); the modal body's
    // rigid properties come from the FE mass matrix and must agree with them.
    let fw = e6::flywheel(&e6::FlywheelDims::default()).unwrap();
    let (k, m) = fw.model.assemble(MassKind::Consistent).unwrap();
    let cb = craig_bampton(&k, &m, &fw.boundary_dofs(), ModeSelection::UpToHz(5000.0)).unwrap();
    let body = ModalBody::from_craig_bampton(
        "flywheel",
        &cb,
        &fw.model.nodes,
        &m,
        &fw.interface_refs(),
        ModalBasis::Orthonormal,
        DEFAULT_DAMPING_RATIO,
    )
    .unwrap();
    assert!((body.mass - 85.23).abs() < 1e-9);
    assert!((body.inertia_com[(2, 2)] - 2.454628).abs() < 1e-9);
    // Ixx is not imposed: the rim proportions put it near Table 5.2's 1.32959 kg m^2.
    assert!(
        (body.inertia_com[(0, 0)] / 1.32959 - 1.0).abs() < 0.05,
        "{}",
        body.inertia_com[(0, 0)]
    );
    let rod = e6::conrod(&e6::ConrodDims::default()).unwrap();
    let (_, m) = rod.model.assemble(MassKind::Consistent).unwrap();
    let r = flexbody::fe::rigid_modes(&rod.model.nodes);
    let (mass, _, jo, _) = flexbody::fe::rigid_properties(&(r.transpose() * &m * &r));
    assert!((mass - 2.01).abs() < 1e-9 && (jo[(2, 2)] - 0.045745).abs() < 1e-9);
}

/// Rigid mass properties `(mass, centre of mass, J about the origin, J about the CoM)` of
/// a part's consistent FE mass matrix.
fn rigid(part: &e6::Part) -> (f64, Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let (_, m) = part.model.assemble(MassKind::Consistent).unwrap();
    let r = flexbody::fe::rigid_modes(&part.model.nodes);
    flexbody::fe::rigid_properties(&(r.transpose() * &m * &r))
}

#[test]
fn e6_conrod_matches_e6_data() {
    // The crank train takes the rod's centre of mass and its inertia about it from e6_data;
    // the rod whose modes it uses is this beam model: both must describe the same rod.
    // Expected: e6_data::inertia (Table 5.2 mass and big-end Iz; centre of mass 105.5 mm),
    // and the parallel-axis transfer between the big end and the centre of mass.
    use e6_data::inertia::{CONROD_COM_FROM_BIG_END, CONROD_IZZ_BIG_END, CONROD_IZZ_COM, CONROD_MASS};
    let rod = e6::conrod(&e6::ConrodDims::default()).unwrap();
    let (mass, com, jo, jc) = rigid(&rod);
    assert!((mass - CONROD_MASS).abs() < 1e-12, "{mass}");
    assert!((jo[(2, 2)] - CONROD_IZZ_BIG_END).abs() < 1e-12, "{}", jo[(2, 2)]);
    // centre of mass on the rod axis, 105.54 mm from the big end: e6_data rounds to 0.1 mm
    assert!(com.x.abs() < 1e-15 && com.z.abs() < 1e-15, "{com:?}");
    assert!((com.y - CONROD_COM_FROM_BIG_END).abs() < 5e-5, "beam model {} m vs e6_data {CONROD_COM_FROM_BIG_END} m", com.y);
    // about the centre of mass: I_O - m d^2 (Steiner) for the model's own d, and within the
    // 0.1 mm rounding (2 m d 5e-5 = 2.1e-5 kg m^2) of e6_data's value
    assert!((jc[(2, 2)] - (jo[(2, 2)] - mass * com.y * com.y)).abs() < 1e-12);
    assert!((jc[(2, 2)] - CONROD_IZZ_COM).abs() < 2.2e-5, "{} vs {CONROD_IZZ_COM}", jc[(2, 2)]);
    // and it is admissible (m a b bound) where Table 5.2's value about the CoM is not
    e6_data::admissibility::rod_between_pins("conrod", mass, jc[(2, 2)], com.y, e6_data::engine::CONROD_LENGTH).unwrap();
}

#[test]
fn e6_crankshaft_centre_of_mass_is_e6_datas() {
    // e6_data::inertia::CRANKSHAFT_COM is derived from this model (its doc): the centre of
    // mass of the consistent mass matrix. Independent check of the same number: the
    // first moment of the element masses (lumped mass matrix: each element's mass split
    // to its end nodes, which keeps the element's first moment).
    use e6_data::inertia::CRANKSHAFT_COM;
    let part = e6::crankshaft(&e6::CrankshaftDims::default()).unwrap();
    let (mass, com, jo, _) = rigid(&part);
    assert!((com.y - CRANKSHAFT_COM[1]).abs() < 1e-7, "FE centre of mass y {} m vs e6_data {} m", com.y, CRANKSHAFT_COM[1]);
    assert!(com.y < 0.0, "on the counterweight side");
    assert!(com.x.abs() < 1e-15);
    let (_, lm) = part.model.assemble(MassKind::Lumped).unwrap();
    let (mut m_l, mut s_y, mut s_z) = (0.0, 0.0, 0.0);
    for (i, n) in part.model.nodes.iter().enumerate() {
        let mi = lm[(6 * i, 6 * i)];
        m_l += mi;
        s_y += mi * n.y;
        s_z += mi * n.z;
    }
    assert!((m_l - mass).abs() < 1e-9 * mass && (s_y / m_l - com.y).abs() < 1e-9, "lumped {} kg, y {}", m_l, s_y / m_l);
    // e6_data keeps z = 0: the beam model's z offset comes from its axis parts; the
    // unbalanced parts are symmetric about the throw plane, so the product of inertia
    // about the origin vanishes and the centrifugal load acts at z = 0 (e6_data docs)
    assert!(CRANKSHAFT_COM[2] == 0.0 && (s_z / m_l - com.z).abs() < 1e-9 && com.z > 0.005, "z {}", com.z);
    assert!(jo[(1, 2)].abs() < 1e-12 && jo[(0, 1)].abs() < 1e-12 && jo[(0, 2)].abs() < 1e-12, "{jo}");
    // its mass is 3.7 % below Table 5.2's (e6_data keeps the offset, not the first moment)
    assert!((mass / e6_data::inertia::CRANKSHAFT_MASS - 0.9625).abs() < 1e-3, "{mass}");
    eprintln!("E6 crankshaft beam model: {mass:.4} kg, centre of mass {:.4} mm (y), {:.4} mm (z), first moment {:.6} kg m", 1e3 * com.y, 1e3 * com.z, mass * com.y);
}

#[test]
fn modal_body_invariants() {
    // Lumped mass: S_t must equal the explicit sum over nodes sum_i m_i Phi_i (translations).
    let part = e6::crankshaft(&e6::CrankshaftDims::default()).unwrap();
    let (k, m) = part.model.assemble(MassKind::Lumped).unwrap();
    let cb = craig_bampton(&k, &m, &part.boundary_dofs(), ModeSelection::Count(8)).unwrap();
    let att = ModalBody::from_craig_bampton(
        "crank",
        &cb,
        &part.model.nodes,
        &m,
        &part.interface_refs(),
        ModalBasis::Attached(0),
        0.01,
    )
    .unwrap();
    let (_, phi) = att.fe_shapes.as_ref().unwrap();
    for j in 0..att.n_coords() {
        for a in 0..3 {
            let s: f64 = (0..part.model.nodes.len())
                .map(|n| m[(6 * n + a, 6 * n + a)] * phi[(6 * n + a, j)])
                .sum();
            assert!((s - att.s_trans[(a, j)]).abs() < 1e-9 * (1.0 + s.abs()));
        }
    }
    assert!(att.s_trans.amax() > 1e-3, "attached frame must couple");
    // The attached node does not deflect in its own frame.
    assert!(att.phi_interface.rows(0, 6).amax() == 0.0);
    // Orthonormal basis: M_ff = I, modes M-orthogonal to rigid motion (S = 0).
    let ort = ModalBody::from_craig_bampton(
        "crank",
        &cb,
        &part.model.nodes,
        &m,
        &part.interface_refs(),
        ModalBasis::Orthonormal,
        0.01,
    )
    .unwrap();
    let orth_err = (&ort.mass_matrix - DMatrix::identity(ort.n_coords(), ort.n_coords())).amax();
    assert!(orth_err < 1e-6, "M_ff - I = {orth_err:e}");
    assert!(
        ort.s_trans.amax() < 1e-6 && ort.s_rot.amax() < 1e-6,
        "{} {}",
        ort.s_trans.amax(),
        ort.s_rot.amax()
    );
    // Damping: C = diag(2 zeta omega) in the orthonormal basis.
    for j in 0..ort.n_coords() {
        let w = 2.0 * PI * ort.frequencies_hz[j];
        assert!((ort.damping_matrix[(j, j)] - 0.02 * w).abs() < 1e-6 * w);
    }
    // Gyroscopic coupling G_z - G_z^T is skew; H_zz is symmetric positive semidefinite.
    let f = ort.field.as_ref().unwrap();
    let gz = &f.g[2] - f.g[2].transpose();
    assert!((&gz + gz.transpose()).amax() < 1e-12);
    assert!((&f.h[2][2] - f.h[2][2].transpose()).amax() < 1e-9 * f.h[2][2].amax());
    // Both frames describe the same rigid body.
    assert!((ort.mass - att.mass).abs() < 1e-12 * att.mass);
    assert!((ort.inertia_origin - att.inertia_origin).amax() < 1e-9);
    // The rigid properties equal those of the full FE mass matrix (R^T M R).
    let r = flexbody::fe::rigid_modes(&part.model.nodes);
    let (mass, com, _, jc) = flexbody::fe::rigid_properties(&(r.transpose() * &m * &r));
    assert!(
        (mass - ort.mass).abs() < 1e-9
            && (com - ort.com).norm() < 1e-9
            && (jc - ort.inertia_com).amax() < 1e-9
    );
    // Generalised force of a unit force = the interface row of Phi.
    let q = ort.generalized_force(1, Vector3::new(0.0, 1.0, 0.0), Vector3::zeros());
    for j in 0..ort.n_coords() {
        assert_eq!(q[j], ort.phi_interface[(6 + 1, j)]);
    }
    let _ = Matrix3::<f64>::identity();
}

#[test]
fn invariants_reproduce_the_kinetic_energy() {
    // Reference: T = 1/2 V^T M V evaluated on the full FE field with
    // V = R [v; w] + sum_a w_a E_a Phi q + Phi q' (modal module docs); the invariant
    // expansion must give the same number (to round-off) in both bases.
    let part = e6::conrod(&e6::ConrodDims::default()).unwrap();
    let (k, m) = part.model.assemble(MassKind::Consistent).unwrap();
    let cb = craig_bampton(&k, &m, &part.boundary_dofs(), ModeSelection::Count(6)).unwrap();
    for basis in [ModalBasis::Orthonormal, ModalBasis::Attached(0)] {
        let body = ModalBody::from_craig_bampton(
            "conrod",
            &cb,
            &part.model.nodes,
            &m,
            &part.interface_refs(),
            basis,
            0.01,
        )
        .unwrap();
        let n = body.n_coords();
        let q = DVector::from_fn(n, |i, _| 1e-3 * (1.0 + i as f64).sin());
        let qd = DVector::from_fn(n, |i, _| 0.2 * (2.0 + i as f64).cos());
        let (v, w) = (Vector3::new(1.5, -2.0, 0.3), Vector3::new(3.0, -1.0, 188.0));
        let (_, phi) = body.fe_shapes.as_ref().unwrap();
        let r = flexbody::fe::rigid_modes(&part.model.nodes);
        let x = DVector::from_column_slice(&[v.x, v.y, v.z, w.x, w.y, w.z]);
        let mut vel = &r * &x + phi * &qd;
        for a in 0..3 {
            vel += flexbody::modal::cross_field(a, phi) * &q * w[a];
        }
        let t_full = 0.5 * vel.dot(&(&m * &vel));
        let t_inv = body.kinetic_energy(v, w, &q, &qd).unwrap();
        assert!(
            (t_inv / t_full - 1.0).abs() < 1e-9,
            "{basis:?}: {t_inv} vs {t_full}"
        );
    }
}

/// Implicit midpoint for `M q'' + C q' + K q = 0`; conserves quadratic energy exactly when
/// C = 0 (Hairer, Lubich & Wanner, Geometric Numerical Integration, Thm IV.2.1).
fn midpoint_run(body: &ModalBody, q0: &DVector<f64>, steps: usize, h: f64) -> Vec<f64> {
    let (m, c, k) = (
        &body.mass_matrix,
        &body.damping_matrix,
        &body.stiffness_matrix,
    );
    let lhs = m + c * (0.5 * h) + k * (0.25 * h * h);
    let lu = lhs.clone().lu();
    let (mut q, mut v) = (q0.clone(), DVector::zeros(q0.len()));
    let mut e = vec![body.elastic_energy(&q, &v)];
    for _ in 0..steps {
        let rhs = (m - c * (0.5 * h) - k * (0.25 * h * h)) * &v - k * &q * h;
        let v1 = lu.solve(&rhs).unwrap();
        q += (&v + &v1) * (0.5 * h);
        v = v1;
        e.push(body.elastic_energy(&q, &v));
    }
    e
}

#[test]
fn flexible_free_run_conserves_energy() {
    // Undamped: energy constant to round-off. Damped (1 %): energy never increases.
    let part = e6::conrod(&e6::ConrodDims::default()).unwrap();
    let (k, m) = part.model.assemble(MassKind::Consistent).unwrap();
    let cb = craig_bampton(
        &k,
        &m,
        &part.boundary_dofs(),
        ModeSelection::ThesisRule {
            highest_frequency_of_interest_hz: 3000.0,
        },
    )
    .unwrap();
    let mut body = ModalBody::from_craig_bampton(
        "conrod",
        &cb,
        &part.model.nodes,
        &m,
        &part.interface_refs(),
        ModalBasis::Attached(0),
        0.0,
    )
    .unwrap();
    let q0 = DVector::from_fn(body.n_coords(), |i, _| {
        1e-5 * ((i as f64 * 1.7).sin() + 0.3)
    });
    let h = 1.0 / (20.0 * body.frequencies_hz[0]);
    let e = midpoint_run(&body, &q0, 2000, h);
    let drift = e.iter().map(|x| (x / e[0] - 1.0).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-10, "relative energy drift {drift}");
    body.set_damping_ratio(DEFAULT_DAMPING_RATIO).unwrap();
    let e = midpoint_run(&body, &q0, 2000, h);
    assert!(e.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-12)));
    assert!(e[e.len() - 1] < 0.9 * e[0]);
}

#[test]
fn torsional_frf_peaks_at_tuned_frequency() {
    // Reference: the torsional eigenfrequency of the unreduced crankshaft FE model with the
    // flywheel inertia (Table 5.2) on its seat; the FRF of the reduced, damped model must
    // peak there (1 % damping: half-power band +-1 %).
    let part = e6::crankshaft(&e6::CrankshaftDims::default()).unwrap();
    let j = Matrix3::from_diagonal(&Vector3::new(1.32959, 1.32959, 2.454628));
    let f_full = flexbody::frf::full_model_torsional_hz(&part, 85.23, j).unwrap();
    let sys = flexbody::frf::crank_with_flywheel(
        &part,
        85.23,
        j,
        ModeSelection::ThesisRule {
            highest_frequency_of_interest_hz: 2.0 * f_full,
        },
        DEFAULT_DAMPING_RATIO,
    )
    .unwrap();
    let (curve, f_peak) = sys.sweep(0.3 * f_full, 3.0 * f_full, 1500).unwrap();
    assert!(
        (f_peak / f_full - 1.0).abs() < 0.01,
        "FRF peak {f_peak} Hz vs torsional mode {f_full} Hz"
    );
    // Low-frequency asymptote: rigid rotation, |H| = 1 / (w J_total) (Ewins, sec. 2.7).
    let f0 = 0.01 * f_full;
    let h0 = sys.mobility(f0).unwrap().norm();
    assert!(curve.len() == 1500);
    let jt = 2.454628 + {
        let (_, m) = part.model.assemble(MassKind::Consistent).unwrap();
        let r = flexbody::fe::rigid_modes(&part.model.nodes);
        (r.transpose() * &m * &r)[(5, 5)]
    };
    let rigid = 1.0 / (2.0 * PI * f0 * jt);
    assert!((h0 / rigid - 1.0).abs() < 0.1, "{h0} vs {rigid}");
}

fn example_beam() -> (BeamModel, Vec<(&'static str, usize)>) {
    // Free-free steel beam along Z, 0.5 m, 20 mm round, interfaces at both ends.
    let mut m = BeamModel::new();
    let a = m.add_node(0.0, 0.0, 0.0);
    let b = m.add_node(0.0, 0.0, 0.5);
    m.add_member(
        a,
        b,
        12,
        Section::circle(0.02),
        Material::E6_STEEL,
        Vector3::x(),
        false,
    );
    (m, vec![("end_a", a), ("end_b", b)])
}

#[test]
fn import_example_set_reproduces_the_beam() {
    // tests/data/beam_* was written by `cargo run --example write_example_set` from
    // example_beam(); importing it must give the same modal body as reducing in memory,
    // and its first free-free bending frequency must match Blevins' 4.73004 within 1 %.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let imp = mtx::import_manifest(&dir.join("beam_manifest.toml")).unwrap();
    assert_eq!(imp.modal_coordinates, 4);
    let body = imp.modal_body(ModalBasis::Orthonormal).unwrap();
    let (model, ifs) = example_beam();
    let (k, m) = model.assemble(MassKind::ConsistentNoRotary).unwrap();
    let bd: Vec<usize> = ifs
        .iter()
        .flat_map(|(_, n)| (0..6).map(move |d| 6 * n + d))
        .collect();
    let cb = craig_bampton(&k, &m, &bd, ModeSelection::Count(4)).unwrap();
    let mem = ModalBody::from_craig_bampton(
        "beam",
        &cb,
        &model.nodes,
        &m,
        &ifs,
        ModalBasis::Orthonormal,
        0.01,
    )
    .unwrap();
    for (a, b) in body.frequencies_hz.iter().zip(&mem.frequencies_hz) {
        assert!((a / b - 1.0).abs() < 1e-9, "{a} vs {b}");
    }
    assert!((body.mass - mem.mass).abs() < 1e-9 * mem.mass);
    assert!((body.com - mem.com).norm() < 1e-9);
    let d: f64 = 0.02;
    let f1 = 4.73004f64.powi(2) / (2.0 * PI * 0.25) * (205.0e9 * d * d / (16.0 * 7850.0)).sqrt();
    assert!(
        (body.frequencies_hz[0] / f1 - 1.0).abs() < 0.01,
        "{} vs {f1}",
        body.frequencies_hz[0]
    );
    assert!(body.field.is_none());
    // A manifest whose sizes do not add up is rejected.
    let bad = dir.join("bad_manifest.toml");
    assert!(mtx::import_manifest(&bad).is_err());
}

#[test]
fn readme_mode_table_pin() {
    // Regression pin of the README's flexbody table ("Flexible bodies", the output of
    // `cargo run -p flexbody --example e6_modes`): the first free-free elastic modes
    // of the tuned E6 parts, printed to 1 Hz, checked at half of it. The independent
    // checks of these modes: e6_modes_within_five_percent (the thesis FE values),
    // the beam element against Euler-Bernoulli closed forms (cantilever and
    // free-free tests above), and the crank train's bending and rod modes against
    // these FE models (units/crank_train/tests/bending_modes.rs, conrod_bending.rs).
    let cases: [(&str, e6::Part, &[f64]); 3] = [
        ("crankshaft", e6::crankshaft(&e6::CrankshaftDims::default()).unwrap(), &[421.0, 516.0, 886.0]),
        ("connecting rod", e6::conrod(&e6::ConrodDims::default()).unwrap(), &[577.0]),
        ("flywheel", e6::flywheel(&e6::FlywheelDims::default()).unwrap(), &[1322.0]),
    ];
    for (name, part, readme) in cases {
        let modes = part.free_modes().unwrap();
        for (i, f_readme) in readme.iter().enumerate() {
            let f = modes.frequency_hz(e6::FREE_FREE_RIGID_MODES + i);
            assert!((f - f_readme).abs() <= 0.5, "{name} mode {}: {f} Hz, README {f_readme} Hz", i + 1);
        }
    }
}
