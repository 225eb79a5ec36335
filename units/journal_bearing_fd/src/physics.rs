//! Physics of the finite-width journal bearing: the 2-D Reynolds equation over
//! the unwrapped film, discretised by finite volumes, with Swift-Stieber
//! (Reynolds) cavitation as a linear complementarity problem, solved by a
//! primal-dual active-set method with banded Cholesky solves (default) or by
//! projected successive over-relaxation (PSOR, `use_psor`).
//!
//! What it is for: the same bearing as `journal_bearing` (same inputs, outputs,
//! parameters) without the short-width approximation, so that a scenario can
//! swap one for the other. Plain functions and structs, SI units, no FMI types;
//! it must never panic and never return a non-finite value for finite inputs.
//!
//! # Model (docs/model.md section 5; Hamrock, Schmid and Jacobson,
//! *Fundamentals of Fluid Film Lubrication* 2004, ch. 7, 10, 12; Christopherson
//! 1941 for the projected relaxation)
//!
//! Frame, film and kinematics as in `journal_bearing`: `theta` from the position
//! of maximum film (global angle `alpha = psi + pi + theta`),
//! `h = c (1 + eps cos theta)`, `A = eps (omega - 2 psi_dot)`, `B = 2 eps_dot`
//! (written without division by `e`). The Reynolds equation with bushing fixed
//! and journal speed `omega`,
//!
//! ```text
//! (1/R^2) d/dtheta(h^3 dp/dtheta) + d/dz(h^3 dp/dz) = 6 eta omega dh/dalpha + 12 eta dh/dt
//! ```
//!
//! becomes, with `p = eta R^2 P / c^2`, `H = h / c`, `zeta = z / R`,
//!
//! ```text
//! d/dtheta(H^3 dP/dtheta) + d/dzeta(H^3 dP/dzeta) = -6 (A sin theta - B cos theta)
//! ```
//!
//! periodic in `theta`, `P = 0` at the edges `z = +-L/2` (ambient), symmetric
//! about the mid-plane (aligned journal), so only `z in [0, L/2]` is solved.
//! Cavitation: `P >= 0`, complementarity with the Reynolds residual
//! (Swift-Stieber / Reynolds condition, not mass conserving). Solvers (see
//! [`solve_field`]): the primal-dual active-set method, exact for the discrete
//! problem (default), or PSOR (Christopherson 1941) to a relative tolerance.
//!
//! Discretisation: node-centred finite volumes, `n_theta` nodes around,
//! `n_z` intervals over the full length (`n_z / 2` unknown rows on the half),
//! `H^3` at the cell faces from the exact film, the source as exact cell
//! averages of `sin` and `cos`. Default grid 72 x 16 (E6, L/D = 2/3): load
//! within 1 % of the grid-converged value up to eps = 0.9 (Richardson estimate
//! in the tests), about 0.2-0.35 ms per warm evaluation. The field is solved
//! normalised by `s = hypot(A, B)` and kept between calls (warm start: the
//! cavitated set extrapolated from its last two solutions starts the
//! active-set iteration, usually one or two solves); the
//! field lives in the unit, which is serialised with the FMU state, so a
//! rollback restarts from the same field.
//!
//! Forces: `F = integral of p (cos theta, sin theta) R dtheta dz` in the
//! line-of-centres frame (trapezoidal rule), then rotated to global X/Y.
//!
//! Friction torque on the journal (about +Z, opposes omega): shear of the
//! journal surface `tau = eta omega R / h + (h / 2R) dp/dtheta` integrated over
//! the **full** film. The Couette part is taken over the whole circumference,
//! also in the cavitated region (full-film Couette there, a documented upper
//! bound; Petroff with its multiplier, `2 pi eta omega R^3 L / (c sqrt(1 - eps^2))`,
//! in closed form); the Poiseuille part integrates by parts exactly to
//! `-(e / 2) F_t` (Hamrock 2004, journal torque), and is evaluated so.
//!
//! Near and beyond eps = 1: as in `journal_bearing`, the film is evaluated at
//! `eps_f = min(eps, 0.999)` and a Greenwood-Tripp asperity load is added from
//! the actual film (see [`tribology::GreenwoodTripp::journal_radial_force`]). At `eps_f = 0.999` the grid does
//! not resolve the pressure spike; the force stays finite (and huge).
//!
//! Optional (`inlet_at_max_film`): `p = 0` held along the line of maximum film
//! (`theta = 0`), i.e. an axial feed groove at ambient pressure there - the
//! boundary condition of Raimondi and Boyd (1958) and of the textbook
//! long-bearing solution. Without it (default) the film is fully periodic.

use e6_data::admissibility::{self, Inadmissible};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use tribology::journal::{assemble, petroff_torque, JournalKinematics, JournalOutputs, JournalParams};
pub use tribology::journal::{EPS_FILM_MAX, OMEGA_REG, W_FLOOR};

/// Bearing data (the shared journal-bearing parameters, reached through
/// `Deref`: `p.radius`, `p.roughness`, ...) and the grid and solver settings.
/// Defaults: E6 main bearing (docs/model.md section 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FdParams {
    /// Radius, length, clearance, viscosity, roughness, boundary friction.
    pub journal: JournalParams,
    /// Grid nodes around the circumference.
    pub n_theta: usize,
    /// Grid intervals over the full length (even).
    pub n_z: usize,
    /// Over-relaxation factor; 0 = automatic (optimal for the uniform film).
    pub sor_omega: f64,
    /// Convergence: max change of the normalised field in a sweep / its maximum.
    pub tolerance: f64,
    /// Sweep limit of one solve.
    pub max_sweeps: usize,
    /// Hold p = 0 along the line of maximum film (Raimondi-Boyd feed condition).
    pub inlet_at_max_film: bool,
    /// Use projected SOR instead of the active-set direct solver.
    pub use_psor: bool,
}

impl Default for FdParams {
    fn default() -> Self {
        FdParams {
            journal: JournalParams::default(),
            n_theta: 72,
            n_z: 16,
            sor_omega: 0.0,
            tolerance: 1e-6,
            max_sweeps: 20_000,
            inlet_at_max_film: false,
            use_psor: false,
        }
    }
}

impl std::ops::Deref for FdParams {
    type Target = JournalParams;
    fn deref(&self) -> &JournalParams {
        &self.journal
    }
}

impl std::ops::DerefMut for FdParams {
    fn deref_mut(&mut self) -> &mut JournalParams {
        &mut self.journal
    }
}

impl FdParams {
    /// Check the parameters; the error names the first one at fault.
    pub fn validate(&self) -> Result<(), Inadmissible> {
        self.journal.validate()?;
        admissibility::positive(&[("tolerance", self.tolerance)])?;
        if !(8..=4096).contains(&self.n_theta) {
            return Err(Inadmissible::new("n_theta", self.n_theta as f64, "must be in 8..=4096"));
        }
        if !(2..=1024).contains(&self.n_z) || self.n_z & 1 == 1 {
            return Err(Inadmissible::new("n_z", self.n_z as f64, "must be even and in 2..=1024"));
        }
        if !(self.sor_omega == 0.0 || (self.sor_omega > 0.0 && self.sor_omega < 2.0)) {
            return Err(Inadmissible::new("sor_omega", self.sor_omega, "must be 0 (automatic) or in (0, 2)"));
        }
        if self.max_sweeps == 0 {
            return Err(Inadmissible::new("max_sweeps", 0.0, "must be > 0"));
        }
        Ok(())
    }

    /// Unknown rows over the half length.
    pub fn rows(&self) -> usize {
        self.n_z / 2
    }

    /// Over-relaxation factor used: the optimum `2 / (1 + sqrt(1 - rho_J^2))` for
    /// the uniform-film operator (Jacobi radius `rho_J` of the periodic x
    /// Dirichlet Laplacian) unless set.
    pub fn omega_sor(&self) -> f64 {
        if self.sor_omega > 0.0 {
            return self.sor_omega;
        }
        let dt = 2.0 * PI / self.n_theta as f64;
        let dz = self.length / self.radius / self.n_z as f64;
        let (ae, az) = (1.0 / (dt * dt), 1.0 / (dz * dz));
        let rho = (ae + az * (PI / self.n_z as f64).cos()) / (ae + az);
        (2.0 / (1.0 + (1.0 - rho * rho).sqrt())).min(1.95)
    }
}

/// Vogel viscosity of the oil from its temperature (the shared law with its clamp).
pub use tribology::journal::oil_viscosity as vogel_viscosity;

/// The normalised pressure field kept between calls (warm start).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Field {
    /// `P / hypot(A, B)` at node (i, j), index `i * rows + j`; empty = cold.
    pub p: Vec<f64>,
    /// `(eps, a, b)` the field was solved for: the same problem again is not re-solved.
    pub key: Option<[f64; 3]>,
    /// The cavitated (active) set of the active-set solution for `key`, index as `p`
    /// (empty after PSOR): with it the factorisation is rebuilt bit for bit after a
    /// state restore, which does not carry [`Field::factor`].
    #[serde(default)]
    pub cavitated: Vec<bool>,
    /// The signed solutions of the last two active-set solves, index as `p`
    /// (`[last, the one before]`; empty after PSOR or before two solves): the
    /// pressure at free nodes, the Reynolds residual over the diagonal (`<= 0`)
    /// at cavitated ones. Their linear extrapolation predicts the cavitated set
    /// of the next solve (its warm start; the solution does not depend on it).
    /// Single precision: only their signs matter. Serialised, so a rollback
    /// repeats the same iterations.
    #[serde(default)]
    pub signed: [Vec<f32>; 2],
    /// The banded Cholesky factor of the free-node matrix of the solution for
    /// `key` (a cache for the linearisation, [`force_jacobian`]; never serialised).
    #[serde(skip)]
    factor: Option<Factor>,
    /// The grid's trigonometry (a function of `n_theta` only, computed once; never serialised).
    #[serde(skip)]
    grid: Option<std::sync::Arc<Grid>>,
}

impl Field {
    /// The [`Grid`] for `nt` columns, computed on first use.
    fn grid(&mut self, nt: usize) -> std::sync::Arc<Grid> {
        if self.grid.as_ref().is_some_and(|g| g.cos_t.len() != nt) {
            self.grid = None;
        }
        self.grid.get_or_insert_with(|| std::sync::Arc::new(Grid::new(nt))).clone()
    }
}

/// The trigonometric values of the grid that the coefficients, sources and
/// load sums use, per column `i` (`t = i dt`, `dt = 2 pi / n_theta`), each
/// computed by the same expression as where it is used, so tabulating them
/// changes no result.
#[derive(Clone, Debug, Default)]
struct Grid {
    /// `cos t`, `cos(t - dt/2)`, `cos(t + dt/2)`: the film at the node and faces.
    cos_t: Vec<f64>,
    cos_tm: Vec<f64>,
    cos_tp: Vec<f64>,
    /// [`cell_averages`] of `sin` and `cos` over the cell.
    s_avg: Vec<f64>,
    c_avg: Vec<f64>,
    /// `(sin t, cos t)` as `sin_cos` gives them (the load sums).
    sin_f: Vec<f64>,
    cos_f: Vec<f64>,
}

impl Grid {
    fn new(nt: usize) -> Grid {
        let dt = 2.0 * PI / nt as f64;
        let mut g = Grid::default();
        for i in 0..nt {
            let t = i as f64 * dt;
            let (tm, tp) = (t - 0.5 * dt, t + 0.5 * dt);
            g.cos_t.push(t.cos());
            g.cos_tm.push(tm.cos());
            g.cos_tp.push(tp.cos());
            let (s_avg, c_avg) = cell_averages(t, dt);
            g.s_avg.push(s_avg);
            g.c_avg.push(c_avg);
            let (st, ct) = t.sin_cos();
            g.sin_f.push(st);
            g.cos_f.push(ct);
        }
        g
    }
}

/// Fields are equal when their solutions are (the kept factor is a cache).
impl PartialEq for Field {
    fn eq(&self, other: &Field) -> bool {
        self.p == other.p && self.key == other.key && self.cavitated == other.cavitated
    }
}

/// How a solve went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveStats {
    /// PSOR sweeps, or linear solves of the active-set method.
    pub sweeps: usize,
    pub converged: bool,
}

/// Everything the bearing reports for one state: the shared journal-bearing
/// outputs (reached through `Deref`: `o.fx`, ...) and the maximum pressure.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BearingOutputs {
    pub journal: JournalOutputs,
    /// Maximum film pressure [Pa].
    pub p_max: f64,
}

impl std::ops::Deref for BearingOutputs {
    type Target = JournalOutputs;
    fn deref(&self) -> &JournalOutputs {
        &self.journal
    }
}

/// Finite-volume coefficients of the normalised problem, per column `i`:
/// east/west face conductances `H^3/dtheta^2`, axial `H^3/dzeta^2`, source.
struct Coeffs {
    ae: Vec<f64>,
    aw: Vec<f64>,
    az: Vec<f64>,
    src: Vec<f64>,
}

fn coefficients(params: &FdParams, g: &Grid, eps: f64, a: f64, b: f64) -> Coeffs {
    let nt = params.n_theta;
    let dt = 2.0 * PI / nt as f64;
    let dz = params.length / params.radius / params.n_z as f64;
    let mut k = Coeffs { ae: vec![0.0; nt], aw: vec![0.0; nt], az: vec![0.0; nt], src: vec![0.0; nt] };
    // h of the cosine at the node or face
    let h = |c: f64| 1.0 + eps * c;
    for i in 0..nt {
        k.ae[i] = h(g.cos_tp[i]).powi(3) / (dt * dt);
        k.aw[i] = h(g.cos_tm[i]).powi(3) / (dt * dt);
        k.az[i] = h(g.cos_t[i]).powi(3) / (dz * dz);
        k.src[i] = 6.0 * (a * g.s_avg[i] - b * g.c_avg[i]);
    }
    k
}

/// Exact averages of `sin` and `cos` over the cell `[t - dt/2, t + dt/2]`.
fn cell_averages(t: f64, dt: f64) -> (f64, f64) {
    let (tm, tp) = (t - 0.5 * dt, t + 0.5 * dt);
    ((tm.cos() - tp.cos()) / dt, (tp.sin() - tm.sin()) / dt)
}

/// `d/d eps` of the conductances of [`coefficients`] (`d H^3 = 3 H^2 cos theta`), source zero.
fn coefficients_deps(params: &FdParams, g: &Grid, eps: f64) -> Coeffs {
    let nt = params.n_theta;
    let dt = 2.0 * PI / nt as f64;
    let dz = params.length / params.radius / params.n_z as f64;
    // of the cosine at the node or face
    let dh3 = |c: f64| 3.0 * (1.0 + eps * c).powi(2) * c;
    let mut k = Coeffs { ae: vec![0.0; nt], aw: vec![0.0; nt], az: vec![0.0; nt], src: vec![0.0; nt] };
    for i in 0..nt {
        k.ae[i] = dh3(g.cos_tp[i]) / (dt * dt);
        k.aw[i] = dh3(g.cos_tm[i]) / (dt * dt);
        k.az[i] = dh3(g.cos_t[i]) / (dz * dz);
    }
    k
}

/// Solve the normalised Reynolds problem `d(H^3 dP)/dtheta + d(H^3 dP)/dzeta = -6 (a sin - b cos)`
/// with `P >= 0` (for `hypot(a, b) = 1`) in place in `field` (resized and
/// zeroed if its size is wrong), warm-started from its content.
///
/// Default: the primal-dual active-set method (Hintermueller, Ito and Kunisch
/// 2003; for this M-matrix it terminates in finitely many steps) with an exact
/// banded Cholesky solve of the free nodes per step - the warm start is the
/// cavitated set extrapolated from the field's last two solutions
/// ([`Field::signed`]; the last set before two solves), so a correctly
/// predicted set costs one solve. The
/// result is the exact discrete complementarity solution, independent of the
/// warm start; it is cached (the same `(eps, a, b)` again returns at once).
/// With `use_psor` (or if the active set does not settle in 50 steps)
/// projected SOR to the relative `tolerance`.
pub fn solve_field(params: &FdParams, eps: f64, a: f64, b: f64, field: &mut Field, tolerance: f64) -> SolveStats {
    let nt = params.n_theta;
    let m = params.rows();
    if field.p.len() != nt * m {
        field.p = vec![0.0; nt * m];
    }
    let key = [eps, a, b];
    if field.key == Some(key) {
        return SolveStats { sweeps: 0, converged: true };
    }
    field.key = None;
    let k = coefficients(params, &field.grid(nt), eps, a, b);
    if !params.use_psor {
        let stats = active_set(params, &k, field);
        if stats.converged {
            field.key = Some(key);
            return stats;
        }
    }
    // PSOR results depend on the tolerance: never cached, and not linearised.
    field.cavitated.clear();
    field.factor = None;
    field.signed = Default::default();
    psor(params, &k, field, tolerance)
}

/// Position of column `i` in the interleaved order 0, 1, n-1, 2, n-2, ...
/// (neighbours, including the periodic pair (0, n-1), are at most 2 apart).
fn interleave(nt: usize) -> Vec<usize> {
    let mut pos = vec![0; nt];
    for step in 1..nt {
        let i = if step % 2 == 1 { step.div_ceil(2) } else { nt - step / 2 };
        pos[i] = step;
    }
    pos
}

/// Symmetric banded matrix (lower band) with its Cholesky factorisation in place.
///
/// Stored by columns: column `j` holds rows `j ..= j + bw` contiguously (entries
/// past `n` are padding), so the factorisation is right-looking (each finished
/// column updates the trailing band by contiguous, independent multiply-subtracts)
/// and the forward solve is a sequence of contiguous updates. Each entry receives
/// exactly the operations of the row-oriented (dot product) Cholesky in the same
/// order (`a_ij - l_i0 l_j0 - l_i1 l_j1 - ...`, `k` increasing), so the factor and
/// the solutions are bit for bit those of the row-oriented code (tested against it).
#[derive(Clone, Debug, Default)]
struct Band {
    n: usize,
    bw: usize,
    a: Vec<f64>,
}

impl Band {
    /// Zero `n x n` with bandwidth `bw` (rounded up to 8 or 16, the widths with
    /// fixed-size kernels: the extra band entries are zero and stay exactly zero,
    /// so they change no result), reusing the allocation.
    fn reset(&mut self, n: usize, bw: usize) {
        self.n = n;
        self.bw = if bw <= 8 { 8 } else if bw <= 16 { 16 } else { bw };
        self.a.clear();
        self.a.resize(n * (self.bw + 1), 0.0);
    }
    #[inline]
    fn at(&self, i: usize, j: usize) -> usize {
        // row i in [j, j + bw] of column j
        j * (self.bw + 1) + i - j
    }
    fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        let k = self.at(i, j);
        self.a[k] += v;
    }
    /// In-place Cholesky `A = L L^T`, the diagonal of `L` stored as its
    /// reciprocal (the solves multiply; divisions dominated the small band); false
    /// if not positive definite.
    fn factor(&mut self) -> bool {
        match self.bw {
            8 => factor_w::<9>(&mut self.a, self.n),
            16 => factor_w::<17>(&mut self.a, self.n),
            bw => (0..self.n).all(|k| factor_column(&mut self.a, bw + 1, k, bw.min(self.n - 1 - k))),
        }
    }
    fn solve(&self, x: &mut [f64]) {
        self.solve_many(&mut [x]);
    }
    /// [`Band::solve`] for several right-hand sides at once, column by column
    /// (the back-substitution's sequential sums of the vectors overlap); each
    /// vector gets exactly the operations of its own solve.
    fn solve_many(&self, xs: &mut [&mut [f64]]) {
        match self.bw {
            8 => solve_w::<9>(&self.a, xs, self.n),
            16 => solve_w::<17>(&self.a, xs, self.n),
            bw => {
                let w = bw + 1;
                for k in 0..self.n {
                    for x in xs.iter_mut() {
                        forward_column(&self.a, w, x, k, bw.min(self.n - 1 - k));
                    }
                }
                for k in (0..self.n).rev() {
                    for x in xs.iter_mut() {
                        backward_column(&self.a, w, x, k, bw.min(self.n - 1 - k));
                    }
                }
            }
        }
    }
}

/// [`Band::factor`] for band storage width `W` (bandwidth `W - 1`): the full
/// columns with the constant length (unrolled), the last ones generic.
fn factor_w<const W: usize>(a: &mut [f64], n: usize) -> bool {
    for k in 0..n {
        let ok = if k + W <= n { factor_column_full::<W>(a, k) } else { factor_column(a, W, k, n - 1 - k) };
        if !ok {
            return false;
        }
    }
    true
}

/// [`Band::solve`] for band storage width `W`, as [`factor_w`].
fn solve_w<const W: usize>(a: &[f64], xs: &mut [&mut [f64]], n: usize) {
    for k in 0..n {
        for x in xs.iter_mut() {
            if k + W <= n {
                forward_column_full::<W>(a, x, k)
            } else {
                forward_column(a, W, x, k, n - 1 - k)
            }
        }
    }
    for k in (0..n).rev() {
        for x in xs.iter_mut() {
            if k + W <= n {
                backward_column_full::<W>(a, x, k)
            } else {
                backward_column(a, W, x, k, n - 1 - k)
            }
        }
    }
}

/// [`factor_column`] with the full length `W - 1` (columns `k .. k + W` exist), on
/// fixed-size arrays (no bounds checks, unrolled).
#[inline(always)]
fn factor_column_full<const W: usize>(a: &mut [f64], k: usize) -> bool {
    let (colk, rest) = a[k * W..(k + W) * W].split_at_mut(W);
    let colk: &mut [f64; W] = colk.try_into().expect("W entries");
    let d = colk[0];
    // also catches NaN
    if d.is_nan() || d <= 0.0 {
        return false;
    }
    let r = 1.0 / d.sqrt();
    colk[0] = r;
    for x in &mut colk[1..] {
        *x *= r;
    }
    for (jj, cj) in rest.chunks_exact_mut(W).enumerate() {
        let jj = jj + 1;
        let ljk = colk[jj];
        for t in 0..W - jj {
            cj[t] -= colk[jj + t] * ljk;
        }
    }
    true
}

/// [`forward_column`] with the full length `W - 1`.
#[inline(always)]
fn forward_column_full<const W: usize>(a: &[f64], x: &mut [f64], k: usize) {
    let col: &[f64; W] = a[k * W..(k + 1) * W].try_into().expect("W entries");
    let xs: &mut [f64; W] = (&mut x[k..k + W]).try_into().expect("W entries");
    let xk = xs[0] * col[0];
    xs[0] = xk;
    for t in 1..W {
        xs[t] -= col[t] * xk;
    }
}

/// [`backward_column`] with the full length `W - 1`.
#[inline(always)]
fn backward_column_full<const W: usize>(a: &[f64], x: &mut [f64], k: usize) {
    let col: &[f64; W] = a[k * W..(k + 1) * W].try_into().expect("W entries");
    let xs: &mut [f64; W] = (&mut x[k..k + W]).try_into().expect("W entries");
    let mut s = xs[0];
    for t in (1..W).rev() {
        s -= col[t] * xs[t];
    }
    xs[0] = s * col[0];
}

/// Column `k` of the right-looking Cholesky (storage width `w`, rows `k + 1 ..= k + len`
/// below the diagonal): scale it by the reciprocal root of its pivot, then
/// `a_ij -= l_ik l_jk` for `k < j <= i <= k + len`. False if the pivot is not positive.
#[inline(always)]
fn factor_column(a: &mut [f64], w: usize, k: usize, len: usize) -> bool {
    let (colk, rest) = a[k * w..].split_at_mut(w);
    let d = colk[0];
    // also catches NaN
    if d.is_nan() || d <= 0.0 {
        return false;
    }
    let r = 1.0 / d.sqrt();
    colk[0] = r;
    for x in &mut colk[1..=len] {
        *x *= r;
    }
    for jj in 1..=len {
        let ljk = colk[jj];
        let cj = &mut rest[(jj - 1) * w..(jj - 1) * w + (len - jj + 1)];
        for (x, &lik) in cj.iter_mut().zip(&colk[jj..=len]) {
            *x -= lik * ljk;
        }
    }
    true
}

/// Step `k` of `L y = b` by columns: `y_k = x_k / l_kk`, then `x_i -= l_ik y_k` below.
#[inline(always)]
fn forward_column(a: &[f64], w: usize, x: &mut [f64], k: usize, len: usize) {
    let col = &a[k * w..k * w + len + 1];
    let xk = x[k] * col[0];
    x[k] = xk;
    for (xi, &l) in x[k + 1..=k + len].iter_mut().zip(&col[1..]) {
        *xi -= l * xk;
    }
}

/// Step `k` of `L^T x = y`: `x_k = (y_k - sum_i l_ik x_i) / l_kk`, `i` decreasing.
#[inline(always)]
fn backward_column(a: &[f64], w: usize, x: &mut [f64], k: usize, len: usize) {
    let col = &a[k * w..k * w + len + 1];
    let mut s = x[k];
    for (xi, &l) in x[k + 1..=k + len].iter().zip(&col[1..]).rev() {
        s -= l * xi;
    }
    x[k] = s * col[0];
}

/// NONE in [`Ordering::map`]: a cavitated node, not an unknown.
const NONE: usize = usize::MAX;

/// The free nodes' order in the banded matrix (cavitated nodes are `p = 0`,
/// not unknowns). A column that is cavitated over the whole length breaks the
/// periodic ring: the columns are then numbered from the next one round to it,
/// rows inside a column (bandwidth at most `rows`); otherwise interleaved
/// ([`interleave`]) theta-major or row-major, the narrower (bandwidth at most
/// `2 rows` or `n_theta`). The bandwidth is the largest index distance of two
/// coupled free nodes.
#[derive(Clone, Debug, Default)]
struct Ordering {
    /// Band index of node `i * rows + j`, or [`NONE`].
    map: Vec<usize>,
    /// Number of free nodes.
    n: usize,
    bw: usize,
}

impl Ordering {
    fn for_set(params: &FdParams, cav: &[bool]) -> Self {
        let (nt, m) = (params.n_theta, params.rows());
        let mut map = vec![NONE; nt * m];
        let mut n = 0;
        let mut number = |q: usize, map: &mut [usize]| {
            if !cav[q] {
                map[q] = n;
                n += 1;
            }
        };
        if let Some(i0) = (0..nt).find(|&i| cav[i * m..(i + 1) * m].iter().all(|&c| c)) {
            for step in 1..=nt {
                let i = (i0 + step) % nt;
                for j in 0..m {
                    number(i * m + j, &mut map);
                }
            }
        } else {
            let pos = interleave(nt);
            let mut cols = vec![0; nt];
            for (i, &p) in pos.iter().enumerate() {
                cols[p] = i;
            }
            if 2 * m <= nt {
                for &i in &cols {
                    for j in 0..m {
                        number(i * m + j, &mut map);
                    }
                }
            } else {
                for j in 0..m {
                    for &i in &cols {
                        number(i * m + j, &mut map);
                    }
                }
            }
        }
        let mut bw = 0;
        for i in 0..nt {
            let ie = (i + 1) % nt;
            for j in 0..m {
                let r = map[i * m + j];
                if r == NONE {
                    continue;
                }
                for nb in [map[ie * m + j], if j + 1 < m { map[i * m + j + 1] } else { NONE }] {
                    if nb != NONE {
                        bw = bw.max(r.abs_diff(nb));
                    }
                }
            }
        }
        Ordering { map, n, bw }
    }
}

/// A factorised free-node matrix with its ordering.
#[derive(Clone, Debug, Default)]
struct Factor {
    band: Band,
    ord: Ordering,
}

/// The matrix of the free nodes of `ord` into `band` (zeroed first) and its
/// right-hand side into `rhs`, band order. Row j = 0 is a half control volume
/// (symmetry plane), scaled by 1/2.
fn assemble_free(k: &Coeffs, nt: usize, m: usize, ord: &Ordering, band: &mut Band, rhs: &mut Vec<f64>) {
    band.reset(ord.n, ord.bw);
    rhs.clear();
    rhs.resize(ord.n, 0.0);
    for i in 0..nt {
        let ie = (i + 1) % nt;
        for j in 0..m {
            let q = i * m + j;
            let r = ord.map[q];
            if r == NONE {
                continue;
            }
            let wj = if j == 0 { 0.5 } else { 1.0 };
            band.add(r, r, wj * (k.ae[i] + k.aw[i] + 2.0 * k.az[i]));
            rhs[r] = wj * k.src[i];
            // east face (the west face is the east face of the neighbour)
            let re = ord.map[ie * m + j];
            if re != NONE {
                band.add(r, re, -wj * k.ae[i]);
            }
            // axial face to j + 1 (edge j + 1 = m is p = 0)
            if j + 1 < m && ord.map[q + 1] != NONE {
                band.add(r, ord.map[q + 1], -k.az[i]);
            }
        }
    }
}

/// `y = K x` over the free nodes with the conductances of `k` (the matrix
/// [`assemble_free`] builds, source ignored; `y = 0` at cavitated nodes), node
/// order `i * rows + j`. With the eps-derivatives of the conductances it is
/// `(dK / d eps) x`.
fn apply_free(k: &Coeffs, cav: &[bool], nt: usize, m: usize, x: &[f64], y: &mut [f64]) {
    for i in 0..nt {
        let (ie, iw) = ((i + 1) % nt, (i + nt - 1) % nt);
        for j in 0..m {
            let q = i * m + j;
            if cav[q] {
                y[q] = 0.0;
                continue;
            }
            let wj = if j == 0 { 0.5 } else { 1.0 };
            let free = |q: usize| if cav[q] { 0.0 } else { x[q] };
            let mut s = wj * ((k.ae[i] + k.aw[i] + 2.0 * k.az[i]) * x[q] - k.ae[i] * free(ie * m + j) - k.ae[iw] * free(iw * m + j));
            if j + 1 < m {
                s -= k.az[i] * free(q + 1);
            }
            if j > 0 {
                s -= k.az[i] * free(q - 1);
            }
            y[q] = s;
        }
    }
}

/// Primal-dual active-set solve (see [`solve_field`]); `sweeps` counts the linear
/// solves. On success the field keeps the solution, its cavitated set and the
/// factor of its free-node matrix.
fn active_set(params: &FdParams, k: &Coeffs, field: &mut Field) -> SolveStats {
    let nt = params.n_theta;
    let m = params.rows();
    let n = nt * m;
    let fixed = |i: usize| params.inlet_at_max_film && i == 0;
    // Warm start: the cavitated set predicted by the linear extrapolation of the
    // last two signed solutions, else the cavitated set of the last field; a
    // cold (all-zero) field starts from the Guembel set (cavitated where the
    // source is negative).
    let cold = field.p.iter().all(|&v| v == 0.0);
    let [last, before] = &field.signed;
    let predict = last.len() == n && before.len() == n;
    let mut cav: Vec<bool> = (0..n)
        .map(|q| {
            if cold {
                k.src[q / m] < 0.0
            } else if predict {
                2.0 * last[q] - before[q] <= 0.0
            } else {
                field.p[q] <= 0.0
            }
        })
        .collect();
    let mut signed = vec![0.0_f32; n];
    for i in 0..nt {
        if fixed(i) {
            for j in 0..m {
                cav[i * m + j] = true;
            }
        }
    }
    let mut stats = SolveStats::default();
    let mut x = vec![0.0; n];
    let Factor { mut band, ord: mut kept } = field.factor.take().unwrap_or_default();
    let mut rhs = Vec::new();
    for it in 1..=50 {
        stats.sweeps = it;
        // The kept factor's ordering is that of the last solution's set: reused
        // when the warm start predicts that set again.
        let ord = if it == 1 && kept.map.len() == n && cav == field.cavitated { std::mem::take(&mut kept) } else { Ordering::for_set(params, &cav) };
        assemble_free(k, nt, m, &ord, &mut band, &mut rhs);
        if !band.factor() {
            return SolveStats { sweeps: it, converged: false };
        }
        band.solve(&mut rhs);
        for (xq, &r) in x.iter_mut().zip(&ord.map) {
            *xq = if r == NONE { 0.0 } else { rhs[r] };
        }
        // Complementarity check and update of the active set.
        let pmax = x.iter().fold(0.0_f64, |a, &b| a.max(b.abs())).max(1e-300);
        let mut changed = false;
        for i in 0..nt {
            if fixed(i) {
                continue;
            }
            let (ie, iw) = ((i + 1) % nt, (i + nt - 1) % nt);
            for j in 0..m {
                let q = i * m + j;
                if cav[q] {
                    // Reynolds residual with p = 0 here: w = -(sum a_nb p_nb + src) must be >= 0.
                    let pn = if j + 1 < m { x[q + 1] } else { 0.0 };
                    let ps = if j == 0 { pn } else { x[q - 1] };
                    let gs = k.ae[i] * x[ie * m + j] + k.aw[i] * x[iw * m + j] + k.az[i] * (pn + ps) + k.src[i];
                    let diag = k.ae[i] + k.aw[i] + 2.0 * k.az[i];
                    signed[q] = (gs / diag) as f32;
                    let scale = diag * pmax;
                    if gs > 1e-12 * scale {
                        cav[q] = false;
                        changed = true;
                    }
                } else {
                    signed[q] = x[q] as f32;
                    if x[q] < -1e-12 * pmax {
                        cav[q] = true;
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            for (p, &v) in field.p.iter_mut().zip(&x) {
                *p = v.max(0.0);
            }
            field.cavitated = cav;
            field.factor = Some(Factor { band, ord });
            let [last, before] = &mut field.signed;
            std::mem::swap(last, before);
            *last = signed;
            stats.converged = true;
            return stats;
        }
    }
    stats
}

/// Projected SOR (Christopherson) to the relative change `tolerance`, from the field.
fn psor(params: &FdParams, k: &Coeffs, field: &mut Field, tolerance: f64) -> SolveStats {
    let nt = params.n_theta;
    let m = params.rows();
    let (ae, aw, az, src) = (&k.ae, &k.aw, &k.az, &k.src);
    let w = params.omega_sor();
    let p = &mut field.p;
    let i_start = if params.inlet_at_max_film {
        p[..m].fill(0.0);
        1
    } else {
        0
    };
    let mut stats = SolveStats::default();
    for sweep in 1..=params.max_sweeps {
        let mut dmax: f64 = 0.0;
        let mut pmax: f64 = 0.0;
        for i in i_start..nt {
            let ie = if i + 1 == nt { 0 } else { i + 1 };
            let iw = if i == 0 { nt - 1 } else { i - 1 };
            let diag = ae[i] + aw[i] + 2.0 * az[i];
            let inv = 1.0 / diag;
            let (ce, cw, cz, si) = (ae[i], aw[i], az[i], src[i]);
            let (be, bw, bi) = (ie * m, iw * m, i * m);
            for j in 0..m {
                let pn = if j + 1 < m { p[bi + j + 1] } else { 0.0 };
                let ps = if j == 0 { pn } else { p[bi + j - 1] };
                let gs = (ce * p[be + j] + cw * p[bw + j] + cz * (pn + ps) + si) * inv;
                let old = p[bi + j];
                let new = (old + w * (gs - old)).max(0.0);
                p[bi + j] = new;
                dmax = dmax.max((new - old).abs());
                pmax = pmax.max(new);
            }
        }
        stats.sweeps = sweep;
        if sweep > 1 && dmax <= tolerance * pmax.max(1e-300) {
            stats.converged = true;
            break;
        }
        if pmax == 0.0 && sweep > 1 {
            // No positive pressure anywhere (cannot happen for a nonzero source, kept as a guard).
            stats.converged = true;
            break;
        }
    }
    stats
}

/// Film force `(F_r, F_t)` in the line-of-centres frame and the maximum
/// pressure from a solved normalised field, for the scale `s = hypot(A, B)`.
pub fn field_forces(params: &FdParams, eta: f64, s: f64, field: &Field) -> (f64, f64, f64) {
    let nt = params.n_theta;
    let m = params.rows();
    let dt = 2.0 * PI / nt as f64;
    let dz = params.length / params.radius / params.n_z as f64;
    let (mut sc, mut ss, mut pm): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let local;
    let g = match field.grid.as_deref() {
        Some(g) if g.cos_t.len() == nt => g,
        _ => {
            local = Grid::new(nt);
            &local
        }
    };
    for i in 0..nt {
        let (st, ct) = (g.sin_f[i], g.cos_f[i]);
        let mut col = 0.0;
        for j in 0..m {
            let v = field.p[i * m + j];
            col += if j == 0 { 0.5 * v } else { v };
            pm = pm.max(v);
        }
        sc += col * ct;
        ss += col * st;
    }
    let r = params.radius;
    let c = params.clearance;
    // Both halves: factor 2; dz_phys = R dzeta; p = eta R^2 s P / c^2.
    let k = 2.0 * eta * r.powi(4) * s / (c * c) * dt * dz;
    (k * sc, k * ss, eta * r * r * s / (c * c) * pm)
}

/// The bearing outputs for journal position `(x, y)` [m], velocity `(vx, vy)`
/// [m/s] and journal speed `omega` [rad/s], viscosity `params.viscosity`,
/// warm-started from `field` (updated). `tolerance` overrides the parameter.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_with(params: &FdParams, field: &mut Field, tolerance: f64, x: f64, y: f64, vx: f64, vy: f64, omega: f64) -> (BearingOutputs, SolveStats) {
    let k = JournalKinematics::new(params.clearance, x, y, vx, vy, omega);
    let s = k.a.hypot(k.b);
    let (fr_film, ft_film, p_max, stats) = if s > 0.0 {
        let stats = solve_field(params, k.eps_f, k.a / s, k.b / s, field, tolerance);
        let (fr, ft, pm) = field_forces(params, params.viscosity, s, field);
        (fr, ft, pm, stats)
    } else {
        (0.0, 0.0, 0.0, SolveStats { sweeps: 0, converged: true })
    };
    // Couette over the full film (Petroff) + the Poiseuille part -(e / 2) F_t.
    let torque = petroff_torque(params, omega, k.eps_f) + -0.5 * k.eps_f * params.clearance * ft_film;
    let journal = assemble(params, &k, omega, (fr_film, ft_film), torque);
    (BearingOutputs { journal, p_max }, stats)
}

/// `d(fx, fy) / d(x, y, vx, vy, omega)`, rows `fx`, `fy` [N/m, N s/m, N s].
pub type ForceJacobian = [[f64; 5]; 2];

pub use tribology::journal::ASPERITY_FD_STEP;

/// Sensitivities of the film force `(F_r, F_t)` [N] of the active-set solution kept
/// in `field` for `key = (eps, a, b)` (`a, b` the kinematic factors over `s`) to
/// the unnormalised kinematic factors `A, B` [1/s] and to `eps`, with the
/// cavitated set frozen: `([dF_r/dA, dF_r/dB, dF_r/deps], [dF_t/dA, ...])`.
///
/// With the set frozen the discrete problem on the free nodes is linear,
/// `K(eps) P = A S_a + B S_b` (`S_a, S_b` the source per unit `A`, `B`), so
/// `dP/dA = K^-1 S_a`, `dP/dB = K^-1 S_b` and `dP/deps = -K^-1 (dK/deps) P`:
/// three back-substitutions with the factor of the solve (rebuilt from the kept
/// set if a state restore dropped it). The loads are the trapezoidal sums of
/// [`field_forces`] over them. `None` if the field holds no active-set solution for `key`.
fn film_partials(params: &FdParams, key: [f64; 3], s: f64, field: &mut Field) -> Option<([f64; 3], [f64; 3])> {
    let (nt, m) = (params.n_theta, params.rows());
    let n = nt * m;
    if field.key != Some(key) || field.cavitated.len() != n || field.p.len() != n {
        return None;
    }
    let [eps, a, b] = key;
    let g = field.grid(nt);
    if field.factor.is_none() {
        let (mut band, mut rhs, ord) = (Band::default(), Vec::new(), Ordering::for_set(params, &field.cavitated));
        assemble_free(&coefficients(params, &g, eps, a, b), nt, m, &ord, &mut band, &mut rhs);
        if !band.factor() {
            return None;
        }
        field.factor = Some(Factor { band, ord });
    }
    let (Factor { band, ord }, cav) = (field.factor.as_ref()?, &field.cavitated);
    let dt = 2.0 * PI / nt as f64;
    let dz = params.length / params.radius / params.n_z as f64;
    let mut dkp = vec![0.0; n];
    apply_free(&coefficients_deps(params, &g, eps), cav, nt, m, &field.p, &mut dkp);
    // Right-hand sides in band order: S_a, S_b (as assemble_free scales the source), -(dK/deps) P.
    let mut rhs = [vec![0.0; ord.n], vec![0.0; ord.n], vec![0.0; ord.n]];
    for i in 0..nt {
        let (s_avg, c_avg) = (g.s_avg[i], g.c_avg[i]);
        for j in 0..m {
            let q = i * m + j;
            let r = ord.map[q];
            if r == NONE {
                continue;
            }
            let wj = if j == 0 { 0.5 } else { 1.0 };
            rhs[0][r] = wj * 6.0 * s_avg;
            rhs[1][r] = -wj * 6.0 * c_avg;
            rhs[2][r] = -dkp[q];
        }
    }
    {
        let [r0, r1, r2] = &mut rhs;
        band.solve_many(&mut [r0, r1, r2]);
    }
    let mut d = ([0.0; 3], [0.0; 3]);
    for i in 0..nt {
        let (st, ct) = (g.sin_f[i], g.cos_f[i]);
        for j in 0..m {
            let r = ord.map[i * m + j];
            if r == NONE {
                continue;
            }
            let wj = if j == 0 { 0.5 } else { 1.0 };
            for (c, v) in rhs.iter().enumerate() {
                d.0[c] += wj * v[r] * ct;
                d.1[c] += wj * v[r] * st;
            }
        }
    }
    // The scale of field_forces: F = kf s sum(P), and s P = A P_a + B P_b.
    let (r, c) = (params.radius, params.clearance);
    let kf = 2.0 * params.viscosity * r.powi(4) / (c * c) * dt * dz;
    let scale = [kf, kf, kf * s];
    for c in 0..3 {
        d.0[c] *= scale[c];
        d.1[c] *= scale[c];
    }
    Some(d)
}

/// Jacobian of the force on the journal `(fx, fy)` with respect to
/// `(x, y, vx, vy, omega)` at the state, with the cavitated set of the solution
/// frozen (exact for the discrete problem wherever no node changes set: the
/// one-sided derivatives differ only by the contribution of the nodes at the
/// cavitation boundary, whose pressure is near zero), viscosity
/// `params.viscosity`. Solves the state first if `field` does not hold it
/// (warm-started, updating `field`).
///
/// Film part: [`film_partials`], chained with the polar frame and with the
/// asperity part added by [`JournalKinematics::force_jacobian`] (as the short
/// bearing's `journal_bearing::physics::force_jacobian`).
///
/// `None` where the polar frame is undefined (`e = 0`), without motion or
/// rotation (`A = B = 0`: the film is not differentiable there), with PSOR,
/// or if the solve did not converge: callers fall back to finite differences.
#[allow(clippy::too_many_arguments)]
pub fn force_jacobian(params: &FdParams, field: &mut Field, x: f64, y: f64, vx: f64, vy: f64, omega: f64) -> Option<ForceJacobian> {
    let c = params.clearance;
    let kin = JournalKinematics::new(c, x, y, vx, vy, omega);
    let JournalKinematics { e, eps_f, a, b, .. } = kin;
    let s = a.hypot(b);
    if params.use_psor || e.is_nan() || e <= 0.0 || s.is_nan() || s <= 0.0 {
        return None;
    }
    let key = [eps_f, a / s, b / s];
    if !solve_field(params, key[0], key[1], key[2], field, params.tolerance).converged {
        return None;
    }
    let (dfr, dft) = film_partials(params, key, s, field)?;
    let (fr_film, ft_film, _) = field_forces(params, params.viscosity, s, field);
    Some(kin.force_jacobian(params, omega, (fr_film, ft_film), dfr, dft))
}

/// [`evaluate_with`] at the parameter tolerance.
pub fn evaluate(params: &FdParams, field: &mut Field, x: f64, y: f64, vx: f64, vy: f64, omega: f64) -> (BearingOutputs, SolveStats) {
    evaluate_with(params, field, params.tolerance, x, y, vx, vy, omega)
}

/// A cold-start evaluation (fresh zero field): the pure function of the state.
pub fn evaluate_cold(params: &FdParams, x: f64, y: f64, vx: f64, vy: f64, omega: f64) -> BearingOutputs {
    evaluate(params, &mut Field::default(), x, y, vx, vy, omega).0
}

#[cfg(test)]
mod band_tests {
    use super::Band;

    /// The row-oriented (dot product) banded Cholesky this crate used before
    /// the column-oriented [`Band`]: the reference it must match bit for bit.
    #[derive(Clone, Debug, Default)]
    struct RowBand {
        n: usize,
        bw: usize,
        a: Vec<f64>,
    }

    impl RowBand {
        /// Zero `n x n` with bandwidth `bw`, reusing the allocation.
        fn reset(&mut self, n: usize, bw: usize) {
            self.n = n;
            self.bw = bw;
            self.a.clear();
            self.a.resize(n * (bw + 1), 0.0);
        }
        #[inline]
        fn at(&self, i: usize, j: usize) -> usize {
            // row i, column j in [i - bw, i]
            i * (self.bw + 1) + j + self.bw - i
        }
        fn add(&mut self, i: usize, j: usize, v: f64) {
            let (i, j) = if i >= j { (i, j) } else { (j, i) };
            let k = self.at(i, j);
            self.a[k] += v;
        }
        /// In-place Cholesky `A = L L^T`, the diagonal of `L` stored as its
        /// reciprocal (the solves multiply; divisions dominated the small band); false
        /// if not positive definite.
        /// Row `i` holds columns `i - bw ..= i` contiguously, so the inner products are slice dots.
        fn factor(&mut self) -> bool {
            let (n, bw) = (self.n, self.bw);
            let w = bw + 1;
            for i in 0..n {
                let i0 = i.saturating_sub(bw);
                let (done, rest) = self.a.split_at_mut(i * w);
                let row_i = &mut rest[..w];
                // off-diagonal entries L[i][j], j = i0 .. i-1
                for j in i0..i {
                    let row_j = &done[j * w..(j + 1) * w];
                    // common columns k in i0 .. j-1
                    // column k sits at row_i[k + bw - i] and row_j[k + bw - j]
                    let (ki, kj) = (i0 + bw - i, i0 + bw - j);
                    let len = j - i0;
                    let pij = j + bw - i;
                    let mut s = row_i[pij];
                    let (ri, rj) = (&row_i[ki..ki + len], &row_j[kj..kj + len]);
                    for (x, y) in ri.iter().zip(rj) {
                        s -= x * y;
                    }
                    row_i[pij] = s * row_j[bw];
                }
                let mut d = row_i[bw];
                for x in &row_i[i0 + bw - i..bw] {
                    d -= x * x;
                }
                // also catches NaN
                if d.is_nan() || d <= 0.0 {
                    return false;
                }
                row_i[bw] = 1.0 / d.sqrt();
            }
            true
        }
        fn solve(&self, x: &mut [f64]) {
            let (n, bw) = (self.n, self.bw);
            let w = bw + 1;
            for i in 0..n {
                let i0 = i.saturating_sub(bw);
                let row = &self.a[i * w..(i + 1) * w];
                let mut s = x[i];
                for (l, xk) in row[i0 + bw - i..bw].iter().zip(&x[i0..i]) {
                    s -= l * xk;
                }
                x[i] = s * row[bw];
            }
            for i in (0..n).rev() {
                let xi = x[i] * self.a[i * w + bw];
                x[i] = xi;
                // subtract column i of L^T from the rows above: x[k] -= L[i][k] x[i]
                let i0 = i.saturating_sub(bw);
                let row = &self.a[i * w..(i + 1) * w];
                for (xk, l) in x[i0..i].iter_mut().zip(&row[i0 + bw - i..bw]) {
                    *xk -= l * xi;
                }
            }
        }
    }


    /// A random symmetric positive definite band matrix (diagonally dominant,
    /// a fraction of the band entries zero as the free-node matrices have).
    fn fill(n: usize, bw: usize, seed: u64) -> Vec<(usize, usize, f64)> {
        let mut state = seed;
        let mut rnd = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut e = Vec::new();
        for i in 0..n {
            e.push((i, i, 2.0 * bw as f64 + 1.0 + rnd()));
            for j in i.saturating_sub(bw)..i {
                let v = rnd();
                if v > 0.3 {
                    e.push((i, j, -(v - 0.3)));
                }
            }
        }
        e
    }

    #[test]
    fn column_cholesky_is_bit_identical_to_the_row_oriented_one() {
        for (n, bw) in [(1, 8), (5, 8), (9, 8), (40, 3), (350, 8), (30, 16), (17, 16), (200, 16), (120, 20)] {
            let entries = fill(n, bw, (n * 31 + bw) as u64);
            let (mut col, mut row) = (Band::default(), RowBand::default());
            col.reset(n, bw);
            row.reset(n, bw);
            for &(i, j, v) in &entries {
                col.add(i, j, v);
                row.add(i, j, v);
            }
            assert!(col.factor() && row.factor());
            for i in 0..n {
                for j in i.saturating_sub(bw)..=i {
                    assert_eq!(col.a[col.at(i, j)].to_bits(), row.a[row.at(i, j)].to_bits(), "n {n} bw {bw} L[{i}][{j}]");
                }
            }
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 0.1).collect();
            let (mut xc, mut xr) = (b.clone(), b.clone());
            col.solve(&mut xc);
            row.solve(&mut xr);
            // several right-hand sides at once: each as solved alone
            let (mut m0, mut m1) = (b.clone(), b.iter().map(|v| 1.0 - v).collect::<Vec<_>>());
            let mut s1 = m1.clone();
            col.solve(&mut s1);
            col.solve_many(&mut [&mut m0, &mut m1]);
            assert!(m0.iter().zip(&xc).chain(m1.iter().zip(&s1)).all(|(u, v)| u.to_bits() == v.to_bits()), "n {n} bw {bw}");
            assert_eq!(xc.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), xr.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "n {n} bw {bw}");
            // and it solves: A x = b
            for (i, &bi) in b.iter().enumerate() {
                let ax: f64 = entries.iter().map(|&(r, c, v)| if r == i { v * xc[c] } else if c == i && r != c { v * xc[r] } else { 0.0 }).sum();
                assert!((ax - bi).abs() < 1e-12 * (1.0 + bi.abs()), "n {n} bw {bw} row {i}: {ax} vs {bi}");
            }
        }
        // not positive definite: refused
        let mut col = Band::default();
        col.reset(3, 1);
        col.add(0, 0, 1.0);
        col.add(1, 0, 2.0);
        col.add(1, 1, 1.0);
        col.add(2, 2, 1.0);
        assert!(!col.factor());
    }
}

#[cfg(test)]
mod grid_tests {
    use super::*;

    /// The tabulated trigonometry is the direct evaluation bit for bit, and the
    /// cell averages are those of sin and cos (closed form: `sin(dt/2) / (dt/2)` times the node value).
    #[test]
    fn grid_tables_are_the_direct_values() {
        for nt in [8, 72, 144] {
            let g = Grid::new(nt);
            let dt = 2.0 * PI / nt as f64;
            let sinc = (0.5 * dt).sin() / (0.5 * dt);
            for i in 0..nt {
                let t = i as f64 * dt;
                assert_eq!(g.cos_t[i].to_bits(), t.cos().to_bits());
                assert_eq!(g.cos_tm[i].to_bits(), (t - 0.5 * dt).cos().to_bits());
                assert_eq!(g.cos_tp[i].to_bits(), (t + 0.5 * dt).cos().to_bits());
                assert_eq!((g.sin_f[i].to_bits(), g.cos_f[i].to_bits()), (t.sin().to_bits(), t.cos().to_bits()));
                assert!((g.s_avg[i] - sinc * t.sin()).abs() < 1e-13 && (g.c_avg[i] - sinc * t.cos()).abs() < 1e-13);
            }
        }
        // the field's cached grid follows the column count
        let mut f = Field::default();
        assert_eq!(f.grid(72).cos_t.len(), 72);
        assert_eq!(f.grid(16).cos_t.len(), 16);
    }
}
