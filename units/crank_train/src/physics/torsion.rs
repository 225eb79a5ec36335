//! Torsional vibration of a multi-throw crankshaft with its flywheel and an optional
//! tuned torsional vibration damper at the free end (docs/model.md section 4.9).
//!
//! The model is the classical lumped one of torsional-vibration practice (Den Hartog,
//! *Mechanical Vibrations*, ch. 5; Ker Wilson, *Practical Solution of Torsional
//! Vibration Problems*, vol. 1): one inertia per throw (the crank segment, the rod's
//! rotating part and the mean of the reciprocating part, `m_rec r^2 / 2`), the flywheel,
//! and the damper ring, joined by torsional springs `G J / L_e` whose equivalent
//! lengths `L_e` come from the throw geometry by **Carter's formula** (B. C. Carter,
//! 1928, as given by Den Hartog, ch. 5, and Ker Wilson, vol. 1):
//!
//! `L_e = (l_j + 0.8 h) + 0.75 l_p (D_j / D_p)^4 + 1.5 r D_j^4 / (h w^3)`
//!
//! for one throw (journal length `l_j` between the webs of neighbouring throws, web
//! thickness `h` and width `w`, pin length `l_p` and diameter `D_p`, crank radius `r`),
//! referred to the journal diameter `D_j`.
//!
//! Degrees of freedom, in order: throws `0 .. n` from the front, the flywheel (`n`), the
//! damper ring (`n + 1`, when present). The coordinates are the angles `phi` *relative to
//! the rigid crank body's rotation* `theta` (the twist superposed on the rigid motion:
//! see [`super::inline`] for how the forcing is formed). `M phi'' + C phi' + K phi = f`.
//!
//! Damping: the shaft sections' damping is stiffness-proportional, `C = beta K` with
//! `beta = 2 zeta_1 / omega_1`, so that the first mode (without damper) has the damping
//! ratio `zeta_1`; the damper adds its own spring and dashpot.
//!
//! Time integration: Newmark's average-acceleration rule (the trapezoidal rule), with
//! the forcing linear over a step, in sub-steps no longer than a tenth of the shortest
//! natural period's `1 / (2 pi)`: second order, unconditionally stable, and without
//! damping and forcing it keeps the quadratic energy exactly.
//!
//! Coupled ([`TorsionCoupling::Coupled`]): the chain's stiffness and damping matrices are
//! taken into the inline crank train's own equations of motion (`super::inline`), and
//! nothing here is stepped.
//!
//! Architecture invariant: plain functions and data, SI units, no FMI types; nothing
//! here feeds back into the rigid crank body (the coupled twist is `super::inline`'s).

use super::linalg::LuK;
use serde::{Deserialize, Serialize};

/// The throw geometry and material the springs come from, and the damping.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TorsionData {
    /// Shear modulus of the crankshaft steel, Pa.
    pub shear_modulus: f64,
    /// Main journal diameter `D_j`, m.
    pub journal_diameter: f64,
    /// Crank pin diameter `D_p`, m.
    pub pin_diameter: f64,
    /// Crank pin length between the webs `l_p`, m.
    pub pin_length: f64,
    /// Web thickness (axial) `h`, m.
    pub web_thickness: f64,
    /// Web width (normal to the throw) `w`, m.
    pub web_width: f64,
    /// Damping ratio of the first mode without damper (stiffness-proportional damping).
    pub damping_ratio: f64,
    /// The tuned damper at the free end (front throw); `None`: no damper.
    pub damper: Option<Damper>,
    /// How the twist meets the crank train's dynamics (docs/model.md section 4.9).
    #[serde(default)]
    pub coupling: TorsionCoupling,
}

/// How the crankshaft's twist meets the rest of the inline crank train.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
pub enum TorsionCoupling {
    /// One way: this module's chain, forced by what the rigid crank body's motion leaves
    /// unbalanced and integrated on its own; nothing acts back on the rigid motion.
    #[default]
    Superposed,
    /// The twists are coordinates of the crank train's own equations of motion (each throw
    /// at its own angle, the chain's springs and damping forces in them): the chain's
    /// stiffness and damping matrices are taken from here, its Newmark stepping is not used.
    Coupled,
}

impl TorsionData {
    /// The E6 throw (`e6_data::inline::torsion`), no damper.
    pub fn e6() -> TorsionData {
        use e6_data::inline::torsion as t;
        TorsionData {
            shear_modulus: t::SHEAR_MODULUS,
            journal_diameter: t::JOURNAL_DIAMETER,
            pin_diameter: t::PIN_DIAMETER,
            pin_length: t::PIN_LENGTH,
            web_thickness: t::WEB_THICKNESS,
            web_width: t::WEB_WIDTH,
            damping_ratio: t::DAMPING_RATIO,
            damper: None,
            coupling: TorsionCoupling::Superposed,
        }
    }
}

/// A torsional vibration damper: a ring on a spring and a dashpot to the front throw.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Damper {
    /// Ring inertia, kg m^2.
    pub inertia: f64,
    /// Spring stiffness, N m/rad; `None`: Den Hartog's optimal tuning for the first mode.
    pub stiffness: Option<f64>,
    /// Dashpot, N m s/rad; `None`: Den Hartog's optimal damping.
    pub damping: Option<f64>,
}

/// Den Hartog's optimum of a damped vibration absorber on a main system of modal
/// inertia `j_main` and natural frequency `omega_n` (Den Hartog, *Mechanical
/// Vibrations*, sec. 3.3): `mu = j_d / j_main`, absorber frequency `omega_n / (1 + mu)`,
/// damping `c = 2 j_d omega_n sqrt(3 mu / (8 (1 + mu)^3))`. Returns `(k, c)`.
pub fn den_hartog_optimum(j_main: f64, omega_n: f64, j_d: f64) -> (f64, f64) {
    let mu = j_d / j_main;
    let wa = omega_n / (1.0 + mu);
    let zeta = (3.0 * mu / (8.0 * (1.0 + mu).powi(3))).sqrt();
    (j_d * wa * wa, 2.0 * j_d * omega_n * zeta)
}

/// Equivalent length of one throw by Carter's formula, m (module docs).
pub fn carter_length(d: &TorsionData, journal_length: f64, crank_radius: f64) -> f64 {
    let (dj, dp, h, w) = (d.journal_diameter, d.pin_diameter, d.web_thickness, d.web_width);
    (journal_length + 0.8 * h) + 0.75 * d.pin_length * (dj / dp).powi(4) + 1.5 * crank_radius * dj.powi(4) / (h * w.powi(3))
}

/// The torsional system: diagonal inertias, stiffness and damping matrices.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Torsion {
    /// Inertias, kg m^2 (throws, flywheel, damper ring).
    pub inertia: Vec<f64>,
    /// Stiffness matrix, N m/rad.
    pub k: Vec<Vec<f64>>,
    /// Damping matrix, N m s/rad.
    pub c: Vec<Vec<f64>>,
    /// Number of throws.
    pub throws: usize,
    /// Undamped natural frequencies of the elastic modes, rad/s, ascending.
    pub omega: Vec<f64>,
}

/// A spring-dashpot between degrees of freedom `a` and `b`.
fn couple(m: &mut [Vec<f64>], a: usize, b: usize, s: f64) {
    m[a][a] += s;
    m[b][b] += s;
    m[a][b] -= s;
    m[b][a] -= s;
}

impl Torsion {
    /// A chain of inertias joined in order by `springs` (`springs[i]` between `i` and
    /// `i + 1`): the throws `0 .. n - 1`, the last one the flywheel; with `damper`, the
    /// ring joined to throw 0 (Den Hartog's optimum for the chain's first mode where
    /// its stiffness or damping is `None`). Stiffness-proportional damping gives the
    /// first mode without damper the ratio `damping_ratio`.
    pub fn chain(inertia: &[f64], springs: &[f64], damping_ratio: f64, damper: Option<&Damper>) -> Result<Torsion, String> {
        let n = inertia.len();
        if n + usize::from(damper.is_some()) > MAX_DOF {
            return Err(format!("a torsional chain has at most {MAX_DOF} inertias with the damper ({n} given)"));
        }
        if n < 2 || springs.len() != n - 1 {
            return Err(format!("a torsional chain needs at least two inertias and one spring between each pair ({n} inertias, {} springs)", springs.len()));
        }
        if let Some(i) = inertia.iter().position(|j| !(*j > 0.0 && j.is_finite())) {
            return Err(format!("inertia {} of the torsional chain is {} (must be positive)", i + 1, inertia[i]));
        }
        if let Some(i) = springs.iter().position(|k| !(*k > 0.0 && k.is_finite())) {
            return Err(format!("torsional stiffness {} is {} N m/rad (must be positive)", i + 1, springs[i]));
        }
        if !(0.0..1.0).contains(&damping_ratio) {
            return Err(format!("torsional damping ratio {damping_ratio} must be in [0, 1)"));
        }
        let mut k = vec![vec![0.0; n]; n];
        for (i, s) in springs.iter().enumerate() {
            couple(&mut k, i, i + 1, *s);
        }
        let mut t = Torsion { inertia: inertia.to_vec(), k: k.clone(), c: vec![vec![0.0; n]; n], throws: n - 1, omega: Vec::new() };
        t.omega = t.natural_frequencies();
        let w1 = t.omega[0];
        let beta = 2.0 * damping_ratio / w1;
        t.c = k.iter().map(|row| row.iter().map(|x| beta * x).collect()).collect();
        if let Some(d) = damper {
            if !(d.inertia > 0.0 && d.inertia.is_finite()) {
                return Err(format!("damper_inertia {} kg m2 must be positive", d.inertia));
            }
            let (j_main, _) = t.modal_inertia_at(0, 0);
            let (ko, co) = den_hartog_optimum(j_main, w1, d.inertia);
            let kd = d.stiffness.unwrap_or(ko);
            let cd = d.damping.unwrap_or(co);
            if !(kd > 0.0 && kd.is_finite()) {
                return Err(format!("damper_stiffness {kd} N m/rad must be positive"));
            }
            if !(cd >= 0.0 && cd.is_finite()) {
                return Err(format!("damper_damping {cd} N m s/rad must not be negative"));
            }
            t.inertia.push(d.inertia);
            for m in [&mut t.k, &mut t.c] {
                for row in m.iter_mut() {
                    row.push(0.0);
                }
                m.push(vec![0.0; n + 1]);
            }
            couple(&mut t.k, 0, n, kd);
            couple(&mut t.c, 0, n, cd);
            t.omega = t.natural_frequencies();
        }
        Ok(t)
    }

    /// Degrees of freedom.
    pub fn n(&self) -> usize {
        self.inertia.len()
    }
    /// Index of the flywheel.
    pub fn flywheel(&self) -> usize {
        self.throws
    }

    /// Undamped natural frequencies `omega` (rad/s) of the elastic modes, ascending, and
    /// their mode shapes (mass-normalised, `phi^T M phi = 1`), by Jacobi rotations of
    /// `M^-1/2 K M^-1/2`; the rigid mode (`omega = 0`) is left out.
    pub fn modes(&self) -> Vec<(f64, Vec<f64>)> {
        let n = self.n();
        let s: Vec<f64> = self.inertia.iter().map(|j| 1.0 / j.sqrt()).collect();
        let mut a: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| s[i] * self.k[i][j] * s[j]).collect()).collect();
        let mut v: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect()).collect();
        let scale: f64 = (0..n).map(|i| a[i][i].abs()).sum::<f64>().max(f64::MIN_POSITIVE);
        for _sweep in 0..100 {
            let off: f64 = (0..n).flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j))).map(|(i, j)| a[i][j] * a[i][j]).sum();
            if off.sqrt() <= 1e-15 * scale {
                break;
            }
            for p in 0..n {
                for q in p + 1..n {
                    if a[p][q] == 0.0 {
                        continue;
                    }
                    let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let t = if theta == 0.0 { 1.0 } else { t };
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let sn = t * c;
                    for k in 0..n {
                        let (akp, akq) = (a[k][p], a[k][q]);
                        a[k][p] = c * akp - sn * akq;
                        a[k][q] = sn * akp + c * akq;
                    }
                    for k in 0..n {
                        let (apk, aqk) = (a[p][k], a[q][k]);
                        a[p][k] = c * apk - sn * aqk;
                        a[q][k] = sn * apk + c * aqk;
                    }
                    for k in 0..n {
                        let (vkp, vkq) = (v[k][p], v[k][q]);
                        v[k][p] = c * vkp - sn * vkq;
                        v[k][q] = sn * vkp + c * vkq;
                    }
                }
            }
        }
        let mut modes: Vec<(f64, Vec<f64>)> = (0..n).map(|m| (a[m][m].max(0.0).sqrt(), (0..n).map(|i| s[i] * v[i][m]).collect())).collect();
        modes.sort_by(|x, y| x.0.total_cmp(&y.0));
        modes.remove(0);
        modes
    }

    /// The undamped natural frequencies of the elastic modes, rad/s, ascending.
    pub fn natural_frequencies(&self) -> Vec<f64> {
        self.modes().into_iter().map(|m| m.0).collect()
    }

    /// Modal inertia of elastic mode `mode` referred to degree of freedom `dof`,
    /// `phi^T M phi / phi_dof^2`, and the mode's frequency (rad/s).
    pub fn modal_inertia_at(&self, mode: usize, dof: usize) -> (f64, f64) {
        let (w, phi) = &self.modes()[mode];
        (1.0 / (phi[dof] * phi[dof]), *w)
    }

    /// `f` less its rigid-body share `M 1 (1^T f) / (1^T M 1)`: what excites the twist.
    pub fn elastic_part(&self, f: &[f64]) -> Vec<f64> {
        let total: f64 = f.iter().sum();
        let j: f64 = self.inertia.iter().sum();
        f.iter().zip(&self.inertia).map(|(x, m)| x - m * total / j).collect()
    }

    /// Kinetic plus elastic energy of the twist, J.
    pub fn energy(&self, s: &TorsionState) -> f64 {
        let n = self.n();
        let mut e = 0.0;
        for i in 0..n {
            e += 0.5 * self.inertia[i] * s.dphi[i] * s.dphi[i];
            for j in 0..n {
                e += 0.5 * s.phi[i] * self.k[i][j] * s.phi[j];
            }
        }
        e
    }

    /// Power of the damping, `-phi'^T C phi'` (W, not positive).
    pub fn damping_power(&self, s: &TorsionState) -> f64 {
        let n = self.n();
        -(0..n).map(|i| (0..n).map(|j| s.dphi[i] * self.c[i][j] * s.dphi[j]).sum::<f64>()).sum::<f64>()
    }

    /// Advance `s` by `h` with the forcing linear from `f0` to `f1` (each already the
    /// elastic part), Newmark average acceleration in sub-steps; adds the work of the
    /// forcing (trapezoidal in each sub-step, exact for the rule) to `s.work`.
    ///
    /// On the stack (the chain has at most [`MAX_DOF`] inertias): the matrices copied once
    /// into fixed arrays, no vector allocated per sub-step; every sum in the order it had
    /// when the sub-steps' vectors were allocated (bit for bit the same twist, checked by
    /// the test `the_step_on_the_stack_is_the_allocating_step_bit_for_bit`).
    pub fn step(&self, s: &mut TorsionState, h: f64, f0: &[f64], f1: &[f64]) -> Result<(), String> {
        let n = self.n();
        if h <= 0.0 {
            return Ok(());
        }
        if n > MAX_DOF || self.k.len() != n || self.c.len() != n || s.phi.len() != n || s.dphi.len() != n || f0.len() != n || f1.len() != n {
            return Err(format!(
                "torsional step: the chain has {n} inertias (at most {MAX_DOF}) but {} stiffness rows, {} damping rows, {} angles, {} rates, {} and {} forcing entries",
                self.k.len(),
                self.c.len(),
                s.phi.len(),
                s.dphi.len(),
                f0.len(),
                f1.len()
            ));
        }
        let w_max = self.omega.last().copied().unwrap_or(0.0);
        let subs = ((h * w_max / 0.1).ceil() as usize).max(1);
        let dt = h / subs as f64;
        let (a0, a1) = (4.0 / (dt * dt), 2.0 / dt);
        let mut k = [[0.0; MAX_DOF]; MAX_DOF];
        let mut c = [[0.0; MAX_DOF]; MAX_DOF];
        for i in 0..n {
            if self.k[i].len() != n || self.c[i].len() != n {
                return Err(format!("torsional step: row {i} of the stiffness or damping matrix has {} or {} entries ({n} inertias)", self.k[i].len(), self.c[i].len()));
            }
            k[i][..n].copy_from_slice(&self.k[i]);
            c[i][..n].copy_from_slice(&self.c[i]);
        }
        let inertia = &self.inertia[..n];
        // effective stiffness K + 2/dt C + 4/dt^2 M, factored once
        let mut keff = [[0.0; MAX_DOF]; MAX_DOF];
        for i in 0..n {
            for j in 0..n {
                keff[i][j] = k[i][j] + a1 * c[i][j] + if i == j { a0 * inertia[i] } else { 0.0 };
            }
        }
        let lu = LuK::factor(&keff, n).map_err(|_| "singular torsional system".to_string())?;
        let force = |tau: f64| -> [f64; MAX_DOF] {
            let mut f = [0.0; MAX_DOF];
            for i in 0..n {
                f[i] = f0[i] + (f1[i] - f0[i]) * tau / h;
            }
            f
        };
        let mv = |m: &[[f64; MAX_DOF]; MAX_DOF], x: &[f64; MAX_DOF], i: usize| (0..n).map(|j| m[i][j] * x[j]).sum::<f64>();
        let (mut phi, mut dphi) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        phi[..n].copy_from_slice(&s.phi);
        dphi[..n].copy_from_slice(&s.dphi);
        let mut fa = force(0.0);
        for step in 0..subs {
            let fb = force((step + 1) as f64 * dt);
            let mut rhs = [0.0; MAX_DOF];
            for i in 0..n {
                let acc = (fa[i] - mv(&c, &dphi, i) - mv(&k, &phi, i)) / inertia[i];
                rhs[i] = fb[i] + inertia[i] * (a0 * phi[i] + 2.0 * a1 * dphi[i] + acc) + (0..n).map(|j| c[i][j] * (a1 * phi[j] + dphi[j])).sum::<f64>();
            }
            let x = lu.solve(&rhs);
            // work of the forcing: the rule's displacement increment is dt (v0 + v1) / 2,
            // so f . dphi by the trapezoid
            s.work += (0..n).map(|i| 0.5 * (fa[i] + fb[i]) * (x[i] - phi[i])).sum::<f64>();
            for i in 0..n {
                dphi[i] = a1 * (x[i] - phi[i]) - dphi[i];
            }
            phi = x;
            fa = fb;
        }
        s.phi.copy_from_slice(&phi[..n]);
        s.dphi.copy_from_slice(&dphi[..n]);
        Ok(())
    }

    /// Steady-state complex amplitudes `X` of `(K - w^2 M + i w C) X = F` for a real
    /// harmonic forcing amplitude `F`: `(re, im)` per degree of freedom (an error at an
    /// undamped natural frequency).
    pub fn frequency_response(&self, omega: f64, f: &[f64]) -> Result<Vec<(f64, f64)>, String> {
        let n = self.n();
        // [[A, -B], [B, A]] [re; im] = [F; 0], A = K - w^2 M, B = w C
        let mut m = vec![vec![0.0; 2 * n]; 2 * n];
        for i in 0..n {
            for j in 0..n {
                let a = self.k[i][j] - if i == j { omega * omega * self.inertia[i] } else { 0.0 };
                let b = omega * self.c[i][j];
                m[i][j] = a;
                m[i][n + j] = -b;
                m[n + i][j] = b;
                m[n + i][n + j] = a;
            }
        }
        let mut rhs = vec![0.0; 2 * n];
        rhs[..n].copy_from_slice(f);
        let x = solve(&factor(&m)?, &rhs);
        Ok((0..n).map(|i| (x[i], x[n + i])).collect())
    }
}

/// The twist state: angles and rates relative to the rigid rotation, and the work done
/// on the twist by its forcing.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct TorsionState {
    pub phi: Vec<f64>,
    pub dphi: Vec<f64>,
    /// Work of the (elastic part of the) forcing since the start, J.
    pub work: f64,
}

impl TorsionState {
    pub fn at_rest(n: usize) -> TorsionState {
        TorsionState { phi: vec![0.0; n], dphi: vec![0.0; n], work: 0.0 }
    }
}

/// Most degrees of freedom of a chain: six throws, the flywheel and the damper ring.
pub const MAX_DOF: usize = super::inline::MAX_CYLINDERS + 2;
/// Most unknowns of the systems solved here (the frequency response's real and
/// imaginary parts).
const NS: usize = 2 * MAX_DOF;

/// The LU factors of the leading block `a` (at most [`NS`] square).
fn factor(a: &[Vec<f64>]) -> Result<LuK<NS>, String> {
    let mut m = [[0.0; NS]; NS];
    for (row, r) in m.iter_mut().zip(a) {
        row[..r.len()].copy_from_slice(r);
    }
    LuK::factor(&m, a.len()).map_err(|_| "singular torsional system".to_string())
}

fn solve(lu: &LuK<NS>, b: &[f64]) -> Vec<f64> {
    let mut v = [0.0; NS];
    v[..b.len()].copy_from_slice(b);
    lu.solve(&v)[..b.len()].to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_and_three_inertias_have_their_closed_forms() {
        // independent values: the closed forms of the free-free two- and three-inertia
        // shafts (Den Hartog, Mechanical Vibrations, sec. 5.2): w^2 = k (J1 + J2) / (J1 J2);
        // for three, w^2 the roots of J1 J2 J3 w^4 - (k1 J3 (J1 + J2) + k2 J1 (J2 + J3)) w^2
        // + k1 k2 (J1 + J2 + J3) = 0
        let (j1, j2, j3, k1, k2) = (0.04, 2.5, 0.3, 4e5, 1.5e5);
        let t = Torsion::chain(&[j1, j2], &[k1], 0.0, None).unwrap();
        let w = (k1 * (j1 + j2) / (j1 * j2)).sqrt();
        assert_eq!(t.omega.len(), 1);
        assert!((t.omega[0] / w - 1.0).abs() < 1e-12, "{} {w}", t.omega[0]);
        let t = Torsion::chain(&[j1, j2, j3], &[k1, k2], 0.0, None).unwrap();
        let (a, b, c) = (j1 * j2 * j3, -(k1 * j3 * (j1 + j2) + k2 * j1 * (j2 + j3)), k1 * k2 * (j1 + j2 + j3));
        let d = (b * b - 4.0 * a * c).sqrt();
        let roots = [((-b - d) / (2.0 * a)).sqrt(), ((-b + d) / (2.0 * a)).sqrt()];
        for (m, r) in t.omega.iter().zip(roots) {
            assert!((m / r - 1.0).abs() < 1e-12, "{m} {r}");
        }
    }

    /// A chain like the E6 inline-4's (four throws, the flywheel), stiffness in N m/rad.
    fn i4_like(damping: f64) -> Torsion {
        Torsion::chain(&[0.036, 0.036, 0.036, 0.036, 2.45], &[4.0e5, 4.0e5, 4.0e5, 4.3e5], damping, None).unwrap()
    }

    #[test]
    fn free_vibration_keeps_its_energy_and_frequency() {
        // conservation law: without damping and forcing, the energy of the twist is
        // constant; the trapezoidal rule keeps it to round-off. And a pure first mode
        // oscillates as phi_0 cos(w_1 t) (w_1 from the eigen solution, checked above
        // against closed forms); the rule's period error is (w dt)^2 / 12.
        let t = i4_like(0.0);
        let (w1, shape) = t.modes()[0].clone();
        let mut s = TorsionState::at_rest(t.n());
        s.phi = shape.iter().map(|x| 1e-3 * x).collect();
        let e0 = t.energy(&s);
        let zero = vec![0.0; t.n()];
        let period = 2.0 * std::f64::consts::PI / w1;
        let steps = 200;
        for _ in 0..steps {
            t.step(&mut s, 0.1 * period, &zero, &zero).unwrap();
        }
        // measured: 2.7e-12 (round-off over 200 steps of 8 sub-steps): bound 1e-11
        assert!(((t.energy(&s) - e0) / e0).abs() < 1e-11, "{}", (t.energy(&s) - e0) / e0);
        assert_eq!(s.work, 0.0);
        // after 20 periods: phi = phi_0 cos(w_1 t) to the rule's phase error
        let err = (0..t.n()).map(|i| (s.phi[i] - 1e-3 * shape[i] * (w1 * steps as f64 * 0.1 * period).cos()).abs()).fold(0.0, f64::max);
        let scale = shape.iter().fold(0.0f64, |m, x| m.max(1e-3 * x.abs()));
        // measured: 7.2e-6 of the amplitude (sub-steps of 0.1 / w_max): bound 2.2e-5
        assert!(err < 2.2e-5 * scale, "{} of {scale}", err / scale);
    }

    #[test]
    fn the_work_of_the_forcing_is_the_energy_without_damping_and_less_with() {
        // energy balance: E(t) - E(0) = work of the forcing - dissipation; the forcing
        // (a 2nd-order torque on the front throw, its rigid share removed) puts energy in
        let run = |damping: f64| {
            let t = i4_like(damping);
            let mut s = TorsionState::at_rest(t.n());
            let f = |time: f64| {
                let mut f = vec![0.0; t.n()];
                f[0] = 300.0 * (2.0 * 188.5 * time).sin();
                t.elastic_part(&f)
            };
            let h = 1e-4;
            for k in 0..500 {
                t.step(&mut s, h, &f(k as f64 * h), &f((k + 1) as f64 * h)).unwrap();
            }
            (t.energy(&s), s.work)
        };
        let (e, w) = run(0.0);
        assert!(w > 1e-3, "{w}");
        // measured: 6.7e-13 relative (round-off): bound 2e-12
        assert!(((e - w) / w).abs() < 2e-12, "{e} {w}");
        let (e, w) = run(0.05);
        assert!(e < 0.9 * w, "{e} {w}");
    }

    /// Den Hartog's amplitude of the main mass with a damped absorber, `x1 / x_st`
    /// (Mechanical Vibrations, sec. 3.3): `g = w / w_n`, `f = w_a / w_n`, `zeta = c / (2 m w_n)`.
    fn den_hartog(mu: f64, f: f64, zeta: f64, g: f64) -> f64 {
        let (g2, f2) = (g * g, f * f);
        let num = (2.0 * zeta * g).powi(2) + (g2 - f2).powi(2);
        let den = (2.0 * zeta * g).powi(2) * (g2 - 1.0 + mu * g2).powi(2) + (mu * f2 * g2 - (g2 - 1.0) * (g2 - f2)).powi(2);
        (num / den).sqrt()
    }

    #[test]
    fn a_damper_on_a_main_inertia_is_den_hartogs_absorber() {
        // independent value: the 2-DOF closed form of the damped vibration absorber (Den
        // Hartog) and its optimum, peak amplification sqrt(1 + 2 / mu). The main system: one
        // inertia on a spring to a flywheel 1e9 times heavier (a wall).
        let (j, k, mu) = (0.1, 4e5, 0.1);
        let damper = Damper { inertia: mu * j, stiffness: None, damping: None };
        let t = Torsion::chain(&[j, j * 1e9], &[k], 0.0, Some(&damper)).unwrap();
        let wn = (k / j).sqrt();
        let (_, c_opt) = den_hartog_optimum(j, wn, mu * j);
        let zeta = c_opt / (2.0 * mu * j * wn);
        let f = 1.0 / (1.0 + mu);
        let x_st = 1.0 / k;
        let mut peak: f64 = 0.0;
        for i in 1..400 {
            let g = 0.5 + i as f64 / 400.0;
            let x = t.frequency_response(g * wn, &[1.0, 0.0, 0.0]).unwrap();
            let amp = (x[0].0 - x[1].0).hypot(x[0].1 - x[1].1) / x_st;
            let hand = den_hartog(mu, f, zeta, g);
            // measured: 3.6e-9 at most (the wall's finite inertia): bound 1e-8
            assert!((amp / hand - 1.0).abs() < 1e-8, "g {g}: {amp} vs {hand}");
            peak = peak.max(amp);
        }
        // Den Hartog's optimum: the fixed points at sqrt(1 + 2 / mu) = 4.58; the optimal
        // damping's maximum lies a little above them (measured: 4.590, +0.17 %; bound
        // +0.5 %), against 1 / |1 - g^2| of the main system alone (10.3 at g = 0.95,
        // infinite at g = 1)
        let fixed = (1.0 + 2.0 / mu).sqrt();
        assert!(peak > fixed && peak < 1.005 * fixed, "{peak} vs {fixed}");
    }

    /// The step as it was before it moved onto the stack (a vector allocated per sub-step
    /// quantity), verbatim: the reference the stack step must equal bit for bit.
    fn allocating_step(t: &Torsion, s: &mut TorsionState, h: f64, f0: &[f64], f1: &[f64]) {
        let n = t.n();
        let w_max = t.omega.last().copied().unwrap_or(0.0);
        let subs = ((h * w_max / 0.1).ceil() as usize).max(1);
        let dt = h / subs as f64;
        let (a0, a1) = (4.0 / (dt * dt), 2.0 / dt);
        let keff: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| t.k[i][j] + a1 * t.c[i][j] + if i == j { a0 * t.inertia[i] } else { 0.0 }).collect()).collect();
        let lu = factor(&keff).unwrap();
        let force = |tau: f64| -> Vec<f64> { (0..n).map(|i| f0[i] + (f1[i] - f0[i]) * tau / h).collect() };
        let mv = |m: &Vec<Vec<f64>>, x: &[f64], i: usize| (0..n).map(|j| m[i][j] * x[j]).sum::<f64>();
        let mut fa = force(0.0);
        for k in 0..subs {
            let fb = force((k + 1) as f64 * dt);
            let acc: Vec<f64> = (0..n).map(|i| (fa[i] - mv(&t.c, &s.dphi, i) - mv(&t.k, &s.phi, i)) / t.inertia[i]).collect();
            let rhs: Vec<f64> = (0..n).map(|i| fb[i] + t.inertia[i] * (a0 * s.phi[i] + 2.0 * a1 * s.dphi[i] + acc[i]) + (0..n).map(|j| t.c[i][j] * (a1 * s.phi[j] + s.dphi[j])).sum::<f64>()).collect();
            let x = solve(&lu, &rhs);
            let v: Vec<f64> = (0..n).map(|i| a1 * (x[i] - s.phi[i]) - s.dphi[i]).collect();
            s.work += (0..n).map(|i| 0.5 * (fa[i] + fb[i]) * (x[i] - s.phi[i])).sum::<f64>();
            s.phi = x;
            s.dphi = v;
            fa = fb;
        }
    }

    #[test]
    fn the_step_on_the_stack_is_the_allocating_step_bit_for_bit() {
        // a pure speed-up: the same sums in the same order, so the same bits, over the
        // i4-like chain with and without a damper, macro steps of 1e-4 s (the shipped
        // inline-4's) and 3e-3 s (many sub-steps), a firing-like forcing on every throw
        let damper = Damper { inertia: 0.01, stiffness: None, damping: None };
        let chains = [i4_like(0.05), Torsion::chain(&[0.036, 0.036, 0.036, 0.036, 2.45], &[4.0e5, 4.0e5, 4.0e5, 4.3e5], 0.05, Some(&damper)).unwrap()];
        for t in &chains {
            for h in [1e-4, 3e-3] {
                let n = t.n();
                let f = |time: f64| {
                    let f: Vec<f64> = (0..n).map(|i| 400.0 * (188.5 * time * (2 + i) as f64 + i as f64).sin() + if i == 0 { 50.0 } else { 0.0 }).collect();
                    t.elastic_part(&f)
                };
                let (mut a, mut b) = (TorsionState::at_rest(n), TorsionState::at_rest(n));
                for k in 0..300 {
                    let (f0, f1) = (f(k as f64 * h), f((k + 1) as f64 * h));
                    t.step(&mut a, h, &f0, &f1).unwrap();
                    allocating_step(t, &mut b, h, &f0, &f1);
                }
                assert!(a.phi.iter().any(|x| x.abs() > 1e-6), "twist excited: {:?}", a.phi);
                let bits = |s: &TorsionState| (s.phi.iter().chain(&s.dphi).map(|x| x.to_bits()).collect::<Vec<_>>(), s.work.to_bits());
                assert_eq!(bits(&a), bits(&b), "n {n}, h {h}: {a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn a_step_of_mismatched_lengths_is_an_error_naming_them() {
        let t = i4_like(0.05);
        let mut s = TorsionState::at_rest(4);
        let e = t.step(&mut s, 1e-4, &[0.0; 5], &[0.0; 5]).unwrap_err();
        assert!(e.contains("5 inertias") && e.contains("4 angles"), "{e}");
    }
}
