//! Modal bodies for a floating-frame-of-reference, small-deformation multi-body model.
//!
//! A [`ModalBody`] is what the crank-train formulation consumes: reduced mass, stiffness
//! and damping in elastic coordinates `q`, the interface (joint) nodes with their dof map,
//! the rigid-body mass properties computed from the FE mass matrix, and the inertia
//! invariants that couple the elastic coordinates to the motion of the body frame.
//!
//! # Kinematics (body frame `B`: origin `r`, rotation matrix `A`, angular velocity `w`
//! in body components)
//!
//! Nodal displacement field in body axes: `u = Phi q` (`Phi`: ndof x nq, 6 dofs per node:
//! translation, small rotation). Interface node `k` sits at
//! `r + A (x_k + Phi_k^t q)` and its triad is rotated by `A (I + [Phi_k^r q]x)`, where
//! `Phi_k^t`, `Phi_k^r` are rows `6k..6k+3` and `6k+3..6k+6` of
//! [`ModalBody::phi_interface`].
//!
//! Velocity of the nodal dof vector in body axes (`v = A^T r'`):
//! `V = R [v; w] + sum_a w_a E_a Phi q + Phi q'`, with `R` the rigid-body modes about the
//! body origin ([`crate::fe::rigid_modes`]) and `E_a` the operator `e_a x (.)` applied
//! to every node's translation and rotation triple. The kinetic energy is
//! `T = 1/2 V^T M V` with the FE mass matrix `M` (Shabana, *Dynamics of Multibody
//! Systems*, 3rd ed., ch. 5, written with the FE mass matrix instead of the lumped sum).
//! Expanding gives the invariants stored here (all for the undeformed geometry):
//!
//! | symbol | field | definition | size |
//! |---|---|---|---|
//! | `m, m c, J_O` | `mass, com, inertia_origin` | `R^T M R` | 6 x 6 |
//! | `S_t` | `s_trans` | translational rows of `R^T M Phi` (= sum m_i Phi_i for lumped masses) | 3 x nq |
//! | `S_r` | `s_rot` | rotational rows of `R^T M Phi` (about the body origin) | 3 x nq |
//! | `M_ff` | `mass_matrix` | `Phi^T M Phi` | nq x nq |
//! | `G_a` | `field.g[a]` | `Phi^T M E_a Phi` | nq x nq |
//! | `H_ab` | `field.h[a][b]` | `(E_a Phi)^T M (E_b Phi)` | nq x nq |
//! | `N_a` | `field.n[a]` | `(E_a Phi)^T M R` | nq x 6 |
//!
//! # Equations the crank train should use
//!
//! Elastic equations (Lagrange on `T` above, exact for that `T`; external nodal loads
//! `F_k, M_k` in body axes enter through `Q = sum_k Phi_k^T [F_k; M_k]`,
//! [`ModalBody::generalized_force`]):
//!
//! ```text
//! M_ff q'' + (C + sum_a w_a (G_a - G_a^T)) q' + (K + sum_a w'_a G_a - sum_ab w_a w_b H_ab) q
//!     = Q - S_t^T (A^T r'' - w x v) - S_r^T w' + sum_a w_a N_a [v; w]
//! ```
//!
//! Rigid-body equations: the body's 6x6 mass matrix is `R^T M R` (use
//! [`ModalBody::rigid_mass_matrix`]), plus the coupling `[S_t; S_r] q''` on the left-hand
//! side of the translation (body axes) and rotation equations; the quadratic
//! velocity terms of order `q` may be dropped for small deformation (keep them if
//! energy drift matters at high speed).
//!
//! Simplest consistent use (what the crank-train unit needs, planar rotation about the
//! crank axis `Z`, `w = (0, 0, omega)`):
//! - translation: `m a + S_t q'' + (rigid terms) = sum F` (body axes),
//! - rotation about Z: `J_zz omega' + (S_r)_z q'' = sum M_z`,
//! - elastic: `M_ff q'' + C q' + (K - omega^2 H_zz) q + omega (G_z - G_z^T) q' + omega' G_z q
//!   = Q - S_t^T a_B - (S_r)_z^T omega' + omega (N_z [v; w])` where `a_B` is the body-axis
//!   acceleration of the origin.
//!
//! With the default [`ModalBasis::Orthonormal`] basis the elastic modes are M-orthogonal
//! to the rigid modes, so `S_t = S_r = 0` to round-off (a mean-axis-like frame, as in
//! ADAMS/Flex with modes 1-6 disabled); interface nodes then move elastically relative
//! to the frame and the joints attach to `x_k + Phi_k q`. With
//! [`ModalBasis::Attached`] the frame is rigidly attached to one interface node (its
//! dofs are removed), `S_t, S_r != 0` and that node does not deflect in the frame.
//! Rigid option: ignore `q` (use only `mass`, `com`, `inertia_*`).
//!
//! Damping: modal, `C = M_ff Psi diag(2 zeta omega_j) Psi^T M_ff` with `Psi` the
//! mass-normalised eigenvectors of `(K_ff, M_ff)`; zeta = 1 % by default (thesis sec. 3.1).
//!
//! Architecture invariant: a `ModalBody` is plain data plus pure helper functions; it
//! never integrates in time and never touches FMI.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3};

use crate::cms::CraigBampton;
use crate::eigen::{generalized_eigen, select, symmetrize};
use crate::fe::{rigid_modes, rigid_properties};
use crate::FlexError;

/// Default modal damping ratio (thesis sec. 3.1: 1 % for all flexible parts).
pub const DEFAULT_DAMPING_RATIO: f64 = 0.01;

/// Choice of elastic coordinates / body frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModalBasis {
    /// Free-free eigenmodes of the Craig-Bampton model with the six rigid modes removed
    /// (mass-normalised: `M_ff = I`, `K_ff = diag(omega^2)`).
    Orthonormal,
    /// Body frame attached to interface node `k` (index into the interface list): the
    /// Craig-Bampton coordinates without that node's six dofs.
    Attached(usize),
}

/// An interface (joint) node.
#[derive(Debug, Clone, PartialEq)]
pub struct InterfaceNode {
    /// Name (e.g. `"main_front"`).
    pub name: String,
    /// Undeformed position in the body frame [m].
    pub position: Vector3<f64>,
    /// Which of `ux, uy, uz, rx, ry, rz` exist as interface dofs.
    pub present: [bool; 6],
}

/// Invariants that need the full FE field (available for bodies built here, not for imports).
#[derive(Debug, Clone)]
pub struct FieldInvariants {
    /// `G_a = Phi^T M E_a Phi`, a = x, y, z.
    pub g: [DMatrix<f64>; 3],
    /// `H_ab = (E_a Phi)^T M (E_b Phi)`.
    pub h: [[DMatrix<f64>; 3]; 3],
    /// `N_a = (E_a Phi)^T M R` (nq x 6).
    pub n: [DMatrix<f64>; 3],
}

/// A reduced flexible body for the floating frame of reference formulation.
#[derive(Debug, Clone)]
pub struct ModalBody {
    /// Name of the part.
    pub name: String,
    /// Basis the elastic coordinates refer to.
    pub basis: ModalBasis,
    /// Interface nodes.
    pub interface: Vec<InterfaceNode>,
    /// Interface dof map (6 n_interface x nq): rows `6k..6k+6` give node k's
    /// `ux, uy, uz, rx, ry, rz` (body axes) per unit `q`; absent dofs are zero rows.
    pub phi_interface: DMatrix<f64>,
    /// Elastic mass `M_ff` [kg, kg m, ... per coordinate scaling].
    pub mass_matrix: DMatrix<f64>,
    /// Elastic stiffness `K_ff`.
    pub stiffness_matrix: DMatrix<f64>,
    /// Modal damping matrix `C`.
    pub damping_matrix: DMatrix<f64>,
    /// Damping ratio used for `C`.
    pub damping_ratio: f64,
    /// Natural frequencies of `(K_ff, M_ff)` [Hz].
    pub frequencies_hz: Vec<f64>,
    /// Total mass [kg].
    pub mass: f64,
    /// Centre of mass in the body frame [m].
    pub com: Vector3<f64>,
    /// Inertia tensor about the body origin [kg m^2].
    pub inertia_origin: Matrix3<f64>,
    /// Inertia tensor about the centre of mass [kg m^2].
    pub inertia_com: Matrix3<f64>,
    /// `S_t` (3 x nq): translational inertia coupling, `sum m_i Phi_i`.
    pub s_trans: DMatrix<f64>,
    /// `S_r` (3 x nq): rotational inertia coupling about the body origin.
    pub s_rot: DMatrix<f64>,
    /// Field invariants (None for imported reduced models).
    pub field: Option<FieldInvariants>,
    /// Full-field mode shapes `Phi` (ndof x nq) and FE node positions, for plotting.
    pub fe_shapes: Option<(Vec<Vector3<f64>>, DMatrix<f64>)>,
}

/// The full FE data behind a reduction: mass matrix, node positions, basis `T` (ndof x n).
pub type FullField<'a> = (&'a DMatrix<f64>, &'a [Vector3<f64>], &'a DMatrix<f64>);

/// Reduced data from which a modal body is built: `q_cb = [u_b; eta]`.
#[derive(Debug, Clone)]
pub struct ReducedModel {
    /// Name.
    pub name: String,
    /// Reduced mass (n x n).
    pub mass: DMatrix<f64>,
    /// Reduced stiffness (n x n).
    pub stiffness: DMatrix<f64>,
    /// Interface nodes.
    pub interface: Vec<InterfaceNode>,
    /// For every boundary coordinate (the first `boundary.len()` of `q_cb`):
    /// `(interface node index, dof 0..6)`.
    pub boundary: Vec<(usize, usize)>,
}

impl ReducedModel {
    /// From a Craig-Bampton reduction whose boundary dofs are whole nodes of the FE
    /// model: `interface` lists `(name, FE node index)`.
    pub fn from_craig_bampton(
        name: &str,
        cb: &CraigBampton,
        nodes: &[Vector3<f64>],
        interface: &[(&str, usize)],
    ) -> Result<Self, FlexError> {
        let mut ifs: Vec<InterfaceNode> = interface
            .iter()
            .map(|(n, i)| InterfaceNode {
                name: n.to_string(),
                position: nodes[*i],
                present: [false; 6],
            })
            .collect();
        let mut boundary = Vec::with_capacity(cb.boundary_dofs.len());
        for &d in &cb.boundary_dofs {
            let node = d / 6;
            let k = interface
                .iter()
                .position(|(_, i)| *i == node)
                .ok_or_else(|| FlexError::Model(format!("boundary dof {d} belongs to node {node}, which is not in the interface list")))?;
            ifs[k].present[d % 6] = true;
            boundary.push((k, d % 6));
        }
        Ok(ReducedModel {
            name: name.to_string(),
            mass: cb.mass.clone(),
            stiffness: cb.stiffness.clone(),
            interface: ifs,
            boundary,
        })
    }

    /// Rigid-body modes in reduced coordinates (n x 6): boundary rows from the interface
    /// positions, modal rows zero (the constraint modes carry rigid motion exactly).
    pub fn rigid_modes(&self) -> DMatrix<f64> {
        let n = self.mass.nrows();
        let mut r = DMatrix::zeros(n, 6);
        for (c, &(k, d)) in self.boundary.iter().enumerate() {
            let rr = rigid_modes(&[self.interface[k].position]);
            for j in 0..6 {
                r[(c, j)] = rr[(d, j)];
            }
        }
        r
    }
}

/// `E_a` applied to a nodal field (6 dofs per node): `e_a x` on translations and rotations.
pub fn cross_field(a: usize, phi: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(phi.nrows(), phi.ncols());
    let nn = phi.nrows() / 6;
    for c in 0..phi.ncols() {
        for n in 0..nn {
            for blk in [0usize, 3] {
                let b = 6 * n + blk;
                let (ux, uy, uz) = (phi[(b, c)], phi[(b + 1, c)], phi[(b + 2, c)]);
                let v = match a {
                    0 => [0.0, -uz, uy],
                    1 => [uz, 0.0, -ux],
                    _ => [-uy, ux, 0.0],
                };
                for i in 0..3 {
                    out[(b + i, c)] = v[i];
                }
            }
        }
    }
    out
}

/// Modal damping matrix `C = M Psi diag(2 zeta omega) Psi^T M` for `(K, M)`, and the
/// frequencies [Hz].
pub fn modal_damping(
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
    zeta: f64,
) -> Result<(DMatrix<f64>, Vec<f64>), FlexError> {
    let modes = generalized_eigen(k, m)?;
    let n = k.nrows();
    let mut d = DMatrix::zeros(n, n);
    for j in 0..n {
        d[(j, j)] = 2.0 * zeta * modes.lambda[j].max(0.0).sqrt();
    }
    let mp = m * &modes.shapes;
    Ok((
        symmetrize(&(&mp * d * mp.transpose())),
        modes.frequencies_hz(),
    ))
}

impl ModalBody {
    /// Builds a modal body from reduced matrices. `full`: optionally the full FE mass
    /// matrix, node positions and the reduction basis `T` (ndof x n), which enables the
    /// field invariants and the mode-shape output.
    pub fn from_reduced(
        red: &ReducedModel,
        basis: ModalBasis,
        damping_ratio: f64,
        full: Option<FullField<'_>>,
    ) -> Result<Self, FlexError> {
        if !(damping_ratio >= 0.0 && damping_ratio.is_finite()) {
            return Err(FlexError::Model(format!(
                "damping ratio {damping_ratio} must be >= 0"
            )));
        }
        let n = red.mass.nrows();
        if red.stiffness.shape() != (n, n) || red.boundary.len() > n {
            return Err(FlexError::Dimension("reduced K/M size mismatch".into()));
        }
        let r = red.rigid_modes();
        // elastic coordinate map q_cb = P q
        let p: DMatrix<f64> = match basis {
            ModalBasis::Orthonormal => {
                let modes = generalized_eigen(&red.stiffness, &red.mass)?;
                if n < 7 {
                    return Err(FlexError::Model(
                        "need more than six reduced coordinates".into(),
                    ));
                }
                let l6 = modes.lambda[5].abs();
                let l7 = modes.lambda[6];
                if l6.is_nan() || l6 > 1e-6 * l7 {
                    return Err(FlexError::Model(format!(
                        "the reduced model does not have six rigid-body modes (lambda_6 = {l6:e}, lambda_7 = {l7:e})"
                    )));
                }
                modes.shapes.columns(6, n - 6).into_owned()
            }
            ModalBasis::Attached(k) => {
                if k >= red.interface.len() || red.interface[k].present != [true; 6] {
                    return Err(FlexError::Model(format!(
                        "attached frame needs interface node {k} with all six dofs"
                    )));
                }
                let keep: Vec<usize> = (0..n)
                    .filter(|&c| c >= red.boundary.len() || red.boundary[c].0 != k)
                    .collect();
                let mut p = DMatrix::zeros(n, keep.len());
                for (j, &c) in keep.iter().enumerate() {
                    p[(c, j)] = 1.0;
                }
                p
            }
        };
        let nq = p.ncols();
        let mff = symmetrize(&(p.transpose() * &red.mass * &p));
        let kff = symmetrize(&(p.transpose() * &red.stiffness * &p));
        let (c, freqs) = modal_damping(&kff, &mff, damping_ratio)?;
        let mrr = r.transpose() * &red.mass * &r;
        let (mass, com, jo, jc) = rigid_properties(&mrr);
        let s = r.transpose() * &red.mass * &p;
        let mut phi_if = DMatrix::zeros(6 * red.interface.len(), nq);
        for (cidx, &(k, d)) in red.boundary.iter().enumerate() {
            for j in 0..nq {
                phi_if[(6 * k + d, j)] = p[(cidx, j)];
            }
        }
        let (field, fe_shapes) = match full {
            Some((mfull, nodes, t)) => {
                let phi = t * &p;
                let rf = rigid_modes(nodes);
                let e: Vec<DMatrix<f64>> = (0..3).map(|a| cross_field(a, &phi)).collect();
                let mphi = mfull * &phi;
                let me: Vec<DMatrix<f64>> = e.iter().map(|ea| mfull * ea).collect();
                let g = [0, 1, 2].map(|a| mphi.transpose() * &e[a]);
                let h = [0, 1, 2].map(|a| [0, 1, 2].map(|b| e[a].transpose() * &me[b]));
                let mr = mfull * &rf;
                let nn = [0, 1, 2].map(|a| e[a].transpose() * &mr);
                (
                    Some(FieldInvariants { g, h, n: nn }),
                    Some((nodes.to_vec(), phi)),
                )
            }
            None => (None, None),
        };
        Ok(ModalBody {
            name: red.name.clone(),
            basis,
            interface: red.interface.clone(),
            phi_interface: phi_if,
            mass_matrix: mff,
            stiffness_matrix: kff,
            damping_matrix: c,
            damping_ratio,
            frequencies_hz: freqs,
            mass,
            com,
            inertia_origin: jo,
            inertia_com: jc,
            s_trans: s.rows(0, 3).into_owned(),
            s_rot: s.rows(3, 3).into_owned(),
            field,
            fe_shapes,
        })
    }

    /// Modal body from a Craig-Bampton reduction of a full FE model (all invariants).
    pub fn from_craig_bampton(
        name: &str,
        cb: &CraigBampton,
        nodes: &[Vector3<f64>],
        m_full: &DMatrix<f64>,
        interface: &[(&str, usize)],
        basis: ModalBasis,
        damping_ratio: f64,
    ) -> Result<Self, FlexError> {
        let red = ReducedModel::from_craig_bampton(name, cb, nodes, interface)?;
        Self::from_reduced(&red, basis, damping_ratio, Some((m_full, nodes, &cb.basis)))
    }

    /// Number of elastic coordinates.
    pub fn n_coords(&self) -> usize {
        self.mass_matrix.nrows()
    }

    /// Index of an interface node by name.
    pub fn interface_index(&self, name: &str) -> Option<usize> {
        self.interface.iter().position(|n| n.name == name)
    }

    /// 6x6 rigid-body mass matrix about the body origin, `[[m I, -m [c]x], [m [c]x, J_O]]`.
    pub fn rigid_mass_matrix(&self) -> Matrix6<f64> {
        let mut m6 = Matrix6::zeros();
        let cx = (self.com * self.mass).cross_matrix();
        for i in 0..3 {
            m6[(i, i)] = self.mass;
            for j in 0..3 {
                m6[(i, 3 + j)] = -cx[(i, j)];
                m6[(3 + i, j)] = cx[(i, j)];
                m6[(3 + i, 3 + j)] = self.inertia_origin[(i, j)];
            }
        }
        m6
    }

    /// Elastic translation and rotation of interface node `k` (body axes) for coordinates `q`.
    pub fn node_deflection(&self, k: usize, q: &DVector<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let rows = self.phi_interface.rows(6 * k, 6) * q;
        (
            Vector3::new(rows[0], rows[1], rows[2]),
            Vector3::new(rows[3], rows[4], rows[5]),
        )
    }

    /// Generalised elastic force of a force and moment (body axes) acting at interface node `k`:
    /// `Q = Phi_k^T [F; M]`.
    pub fn generalized_force(
        &self,
        k: usize,
        force: Vector3<f64>,
        moment: Vector3<f64>,
    ) -> DVector<f64> {
        let fm =
            DVector::from_column_slice(&[force.x, force.y, force.z, moment.x, moment.y, moment.z]);
        self.phi_interface.rows(6 * k, 6).transpose() * fm
    }

    /// Elastic energy `1/2 q^T K q + 1/2 q'^T M q'` of the modal subsystem.
    pub fn elastic_energy(&self, q: &DVector<f64>, qd: &DVector<f64>) -> f64 {
        0.5 * q.dot(&(&self.stiffness_matrix * q)) + 0.5 * qd.dot(&(&self.mass_matrix * qd))
    }

    /// Kinetic energy from the invariants (needs [`FieldInvariants`]; `None` otherwise):
    /// body-axis origin velocity `v`, angular velocity `w`, elastic `q`, `q'`:
    ///
    /// `T = 1/2 x^T (R^T M R) x + sum_a w_a x^T N_a^T q + x^T [S_t; S_r] q'
    ///    + 1/2 sum_ab w_a w_b q^T H_ab q + sum_a w_a q^T G_a^T q' + 1/2 q'^T M_ff q'`,
    /// `x = [v; w]` - the expansion of `1/2 V^T M V` in the module docs.
    pub fn kinetic_energy(
        &self,
        v: Vector3<f64>,
        w: Vector3<f64>,
        q: &DVector<f64>,
        qd: &DVector<f64>,
    ) -> Option<f64> {
        let f = self.field.as_ref()?;
        let x = nalgebra::Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
        let xd = DVector::from_column_slice(x.as_slice());
        let mut t = 0.5 * x.dot(&(self.rigid_mass_matrix() * x));
        let mut s = DMatrix::zeros(6, self.n_coords());
        s.rows_mut(0, 3).copy_from(&self.s_trans);
        s.rows_mut(3, 3).copy_from(&self.s_rot);
        t += xd.dot(&(&s * qd));
        for a in 0..3 {
            t += w[a] * xd.dot(&(f.n[a].transpose() * q));
            t += w[a] * q.dot(&(f.g[a].transpose() * qd));
            for b in 0..3 {
                t += 0.5 * w[a] * w[b] * q.dot(&(&f.h[a][b] * q));
            }
        }
        t += 0.5 * qd.dot(&(&self.mass_matrix * qd));
        Some(t)
    }

    /// Replaces the damping matrix for a new modal damping ratio.
    pub fn set_damping_ratio(&mut self, zeta: f64) -> Result<(), FlexError> {
        let (c, _) = modal_damping(&self.stiffness_matrix, &self.mass_matrix, zeta)?;
        self.damping_matrix = c;
        self.damping_ratio = zeta;
        Ok(())
    }

    /// Keeps only the elastic coordinates of an orthonormal basis with frequency up to
    /// `f_max_hz` (mode truncation after reduction; no effect on an attached basis).
    pub fn truncate_hz(&mut self, f_max_hz: f64) {
        if self.basis != ModalBasis::Orthonormal {
            return;
        }
        let keep: Vec<usize> = (0..self.n_coords())
            .filter(|&j| self.frequencies_hz[j] <= f_max_hz)
            .collect();
        let rows: Vec<usize> = (0..self.phi_interface.nrows()).collect();
        self.mass_matrix = select(&self.mass_matrix, &keep, &keep);
        self.stiffness_matrix = select(&self.stiffness_matrix, &keep, &keep);
        self.damping_matrix = select(&self.damping_matrix, &keep, &keep);
        self.frequencies_hz = keep.iter().map(|&j| self.frequencies_hz[j]).collect();
        self.phi_interface = select(&self.phi_interface, &rows, &keep);
        self.s_trans = select(&self.s_trans, &[0, 1, 2], &keep);
        self.s_rot = select(&self.s_rot, &[0, 1, 2], &keep);
        if let Some(f) = &mut self.field {
            let six: Vec<usize> = (0..6).collect();
            for a in 0..3 {
                f.g[a] = select(&f.g[a], &keep, &keep);
                f.n[a] = select(&f.n[a], &keep, &six);
                for b in 0..3 {
                    f.h[a][b] = select(&f.h[a][b], &keep, &keep);
                }
            }
        }
        if let Some((_, phi)) = &mut self.fe_shapes {
            let r: Vec<usize> = (0..phi.nrows()).collect();
            *phi = select(phi, &r, &keep);
        }
    }
}
