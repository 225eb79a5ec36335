//! The inline crankshaft in bending across the throws: a straight Euler-Bernoulli beam
//! on N + 1 elastic supports (the main-bearing films), quasi-static (docs/model.md
//! section 4.10).
//!
//! What it is for: the static share of the main-bearing loads of a crankshaft that
//! bends, a continuous beam on elastic supports, where the rigid crank body of
//! [`super::inline`] on N + 1 films shares its loads by the films' stiffness alone; and
//! its static condensation onto the journals, the flywheel's deflection and its slope
//! ([`TiltCoupling`]), which the inline crank train's bending coordinates move with
//! (`crankshaft_bending`, [`CrankCoupling`]; without the slope, `flywheel_tilt = false`,
//! [`BeamCoupling`]). And the free-vibration and forced-response analysis of the spinning
//! bending crank with the flywheel's tilt ([`TiltCoupling::whirl`],
//! [`TiltCoupling::forced_response`]: its diametral inertia and the gyroscopic moment of
//! its spin; whirl frequencies forward and backward), against which the crank train's own
//! linearised modes are checked.
//!
//! The beam: nodes at every main bearing, at both faces of every web and at every pin
//! centre, and at the flywheel; between neighbouring nodes one Hermite-cubic
//! Euler-Bernoulli element of the section there (journal `pi E D_j^4 / 64`, pin
//! `pi E D_p^4 / 64`, web `E d w^3 / 12` of its width `w` and radial depth `d`, the
//! smaller of the rectangle's two moments, so that the section is taken isotropic and
//! the two bending planes are one). A straight beam does not model the offset of the pin
//! from the journal axis or the web's own bending in the throw plane (the crank throw is
//! softer than the straight beam says; see the docs for the size of it). Hermite
//! elements solve `EI w'''' = 0` exactly between nodes, so point loads at the nodes and
//! piecewise constant sections give the exact statics of the straight beam.
//!
//! Quasi-static between the masters: the pins follow the journals statically. Their
//! own mode, the first bending mode with every journal held and each throw's mass at its
//! pin ([`CrankBeam::first_mode_on_rigid_supports`]: 1.57 kHz for the E6 inline-4), lies
//! far above the firing orders (order 6 at 1800 rpm is 180 Hz, order 12 360 Hz), so its
//! dynamic amplification is 1.3 % at order 6 and 5.6 % at order 12, where the gas force
//! has little left. The journals and the flywheel are the coupling's coordinates, whose
//! modes on the films do lie in the firing orders (docs/model.md section 4.10).
//!
//! Architecture invariant: plain functions and data, SI units, no FMI types; never the
//! equations of motion: those are [`super::inline`]'s, which takes [`CrankCoupling`] as
//! data (the flywheel's rotary inertia included: the condensed masses here are the
//! analysis's and the tests', not the crank train's).

use super::inline::{Inline, MAX_BEARINGS, MAX_CYLINDERS};
use super::linalg::{LuK, MatK, VecK};
use super::torsion::TorsionData;
use e6_data::admissibility::Inadmissible;
use serde::{Deserialize, Serialize};

/// Most beam nodes: per throw one bearing, two web faces each side and the pin centre,
/// then the last bearing and the flywheel.
pub const MAX_NODES: usize = 6 * MAX_CYLINDERS + 2;
/// Most beam degrees of freedom (deflection and slope per node).
const NB: usize = 2 * MAX_NODES;

/// What the crankshaft's bending adds to the throw dimensions its torsion already has
/// ([`TorsionData`]: journal, pin and webs are the same throw): the steel's Young's
/// modulus, the webs' depth along the throw and whether the flywheel's slope is a
/// coordinate. Its presence in [`Inline::bending`] is the switch that couples the beam
/// into the inline crank train's dynamics.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct BendingData {
    /// Young's modulus of the crankshaft steel, Pa.
    pub youngs_modulus: f64,
    /// Web depth along the throw, m.
    pub web_depth: f64,
    /// The flywheel's slope on its overhang as two coordinates with its diametral inertia
    /// and the gyroscopic moment of its spin ([`TiltCoupling`]; the default); `false`: the
    /// slope condensed out statically ([`BeamCoupling`], the coupling before the tilt, kept
    /// to compare against).
    pub flywheel_tilt: bool,
}

impl BendingData {
    /// The E6 inline engine's (`e6_data::inline::bending`), with the flywheel's tilt.
    pub fn e6() -> BendingData {
        use e6_data::inline::bending;
        BendingData { youngs_modulus: bending::YOUNGS_MODULUS, web_depth: bending::WEB_DEPTH, flywheel_tilt: true }
    }
}

/// The sections and material of the straight beam.
#[derive(Clone, Debug, PartialEq)]
pub struct BeamSections {
    /// Young's modulus of the crankshaft steel, Pa.
    pub youngs_modulus: f64,
    /// Main journal diameter, m.
    pub journal_diameter: f64,
    /// Crank pin diameter, m.
    pub pin_diameter: f64,
    /// Crank pin length between the webs, m.
    pub pin_length: f64,
    /// Web thickness (axial), m.
    pub web_thickness: f64,
    /// Web width (normal to the throw), m.
    pub web_width: f64,
    /// Web depth along the throw, m.
    pub web_depth: f64,
}

impl BeamSections {
    /// The E6 inline engine's throw: journal, pin and web as in its torsion
    /// (`e6_data::inline::torsion`), steel of Table 5.3, the web depth of
    /// `e6_data::inline::bending`.
    pub fn e6() -> BeamSections {
        BeamSections::of(&TorsionData::e6(), &BendingData::e6())
    }

    /// The throw of `torsion` (journal, pin, webs) in the material of `bending`.
    pub fn of(torsion: &TorsionData, bending: &BendingData) -> BeamSections {
        BeamSections {
            youngs_modulus: bending.youngs_modulus,
            journal_diameter: torsion.journal_diameter,
            pin_diameter: torsion.pin_diameter,
            pin_length: torsion.pin_length,
            web_thickness: torsion.web_thickness,
            web_width: torsion.web_width,
            web_depth: bending.web_depth,
        }
    }

    /// Bending stiffness `E I` of the journal, the pin and the web, N m^2.
    pub fn stiffness(&self) -> [f64; 3] {
        let circle = |d: f64| std::f64::consts::PI * d.powi(4) / 64.0;
        let web = self.web_depth * self.web_width.powi(3) / 12.0;
        let web = web.min(self.web_width * self.web_depth.powi(3) / 12.0);
        [self.youngs_modulus * circle(self.journal_diameter), self.youngs_modulus * circle(self.pin_diameter), self.youngs_modulus * web]
    }

    /// Physical admissibility: every dimension and the modulus positive and finite, the
    /// web at least as wide as the pin it carries and deep enough to reach from the axis
    /// to the pin (`d >= r`). Errors name the parameter.
    pub fn validate(&self, crank_radius: f64) -> Result<(), Inadmissible> {
        for (name, x) in [
            ("youngs_modulus", self.youngs_modulus),
            ("journal_diameter", self.journal_diameter),
            ("pin_diameter", self.pin_diameter),
            ("pin_length", self.pin_length),
            ("web_thickness", self.web_thickness),
            ("web_width", self.web_width),
            ("web_depth", self.web_depth),
        ] {
            if !(x > 0.0 && x.is_finite()) {
                return Err(Inadmissible::new(name, x, "must be positive"));
            }
        }
        if self.web_width < self.pin_diameter {
            return Err(Inadmissible::new("web_width", self.web_width, format!("is narrower than the pin it carries (pin_diameter = {} m)", self.pin_diameter)));
        }
        if self.web_depth < crank_radius {
            return Err(Inadmissible::new("web_depth", self.web_depth, format!("does not reach from the axis to the pin (crank radius {crank_radius} m)")));
        }
        Ok(())
    }
}

/// The beam: nodes along the crank axis and one element between each pair.
#[derive(Clone, Debug, PartialEq)]
pub struct CrankBeam {
    /// Axial position of each node, m (front to rear).
    pub z: Vec<f64>,
    /// `E I` of the element from node `i` to `i + 1`, N m^2.
    pub ei: Vec<f64>,
    /// Node of main bearing `j` (from the front).
    pub bearing_node: Vec<usize>,
    /// Node of throw `c`'s pin centre.
    pub pin_node: Vec<usize>,
    /// Node of the flywheel (beyond the last bearing).
    pub flywheel_node: usize,
}

/// The beam condensed onto its journals ([`CrankBeam::condensed`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Condensed {
    /// Journal stiffness `K_r`, (N + 1) x (N + 1), N/m.
    pub stiffness: Vec<Vec<f64>>,
    /// Load transfer `T[i][j]`: the deflection of node `i` when journal `j` moves by one.
    pub transfer: Vec<Vec<f64>>,
}

/// A point force on the beam: the node and the force, N (any one direction normal to the
/// axis; the beam is isotropic, so the two planes are the same problem).
pub type NodeLoad = (usize, f64);

impl CrankBeam {
    /// The beam of the inline engine `e` (throws, bearings and flywheel where `e` puts
    /// them). Each span from bearing to bearing is half a journal, a web, the pin, a
    /// web and half a journal, the throw centred between its bearings; from the last
    /// bearing a journal-diameter shaft to the flywheel.
    pub fn of(e: &Inline, s: &BeamSections) -> Result<CrankBeam, Inadmissible> {
        s.validate(e.base.crank_radius)?;
        let [ej, ep, ew] = s.stiffness();
        let n = e.cylinders;
        let (hp, h) = (0.5 * s.pin_length, s.web_thickness);
        let mut z = Vec::new();
        let mut ei = Vec::new();
        let mut bearing_node = Vec::new();
        let mut pin_node = Vec::new();
        for c in 0..n {
            let (zb, zc) = (e.bearing_z(c), e.throw_z(c));
            // the throw must sit between its bearings with room for the journals
            if !(zb < zc - hp - h && zc + hp + h < e.bearing_z(c + 1)) {
                return Err(Inadmissible::new("mb1_z", e.base.mb1_z, format!("puts throw {} (pin and webs {:.4} m long) outside the span between its main bearings", c + 1, s.pin_length + 2.0 * h)));
            }
            bearing_node.push(z.len());
            for (zi, eij) in [(zb, ej), (zc - hp - h, ew), (zc - hp, ep)] {
                z.push(zi);
                ei.push(eij);
            }
            pin_node.push(z.len());
            for (zi, eij) in [(zc, ep), (zc + hp, ew), (zc + hp + h, ej)] {
                z.push(zi);
                ei.push(eij);
            }
        }
        bearing_node.push(z.len());
        z.push(e.bearing_z(n));
        let flywheel_node = z.len();
        let zf = e.flywheel_z();
        if !(zf > e.bearing_z(n)) {
            return Err(Inadmissible::new("flywheel_z", e.base.flywheel_z, "puts the flywheel inside the last main bearing"));
        }
        ei.push(ej);
        z.push(zf);
        Ok(CrankBeam { z, ei, bearing_node, pin_node, flywheel_node })
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.z.len()
    }

    /// The beam's stiffness matrix (deflection `w` and slope `w'` per node, in that
    /// order: degree of freedom `2 i`, `2 i + 1`), N/m, N, N m.
    pub fn stiffness(&self) -> MatK<NB> {
        let mut k = [[0.0; NB]; NB];
        for (e, ei) in self.ei.iter().enumerate() {
            let l = self.z[e + 1] - self.z[e];
            let s = ei / (l * l * l);
            let ke = [[12.0, 6.0 * l, -12.0, 6.0 * l], [6.0 * l, 4.0 * l * l, -6.0 * l, 2.0 * l * l], [-12.0, -6.0 * l, 12.0, -6.0 * l], [6.0 * l, 2.0 * l * l, -6.0 * l, 4.0 * l * l]];
            for a in 0..4 {
                for b in 0..4 {
                    k[2 * e + a][2 * e + b] += s * ke[a][b];
                }
            }
        }
        k
    }

    /// Static deflection (and slope) of every node under `loads` with a spring of
    /// `supports[j]` N/m at each main bearing: `(K + K_s) u = f`. An error if the
    /// supports cannot hold the beam (fewer than two positive).
    pub fn deflection(&self, supports: &[f64], loads: &[NodeLoad]) -> Result<Vec<f64>, String> {
        if supports.len() != self.bearing_node.len() || supports.iter().any(|k| !(*k >= 0.0 && k.is_finite())) {
            return Err(format!("the crank beam needs one non-negative support stiffness per main bearing ({} given for {})", supports.len(), self.bearing_node.len()));
        }
        let n = 2 * self.nodes();
        let mut k = self.stiffness();
        for (j, ks) in supports.iter().enumerate() {
            k[2 * self.bearing_node[j]][2 * self.bearing_node[j]] += ks;
        }
        let mut f = [0.0; NB];
        for &(node, force) in loads {
            f[2 * node] += force;
        }
        let lu = LuK::factor(&k, n).map_err(|_| "the crank beam's supports do not hold it (singular stiffness)".to_string())?;
        Ok(lu.solve(&f)[..n].to_vec())
    }

    /// The force each main bearing takes from the shaft, `k_j w_j`, N (positive along
    /// the loads' direction).
    pub fn bearing_loads(&self, supports: &[f64], loads: &[NodeLoad]) -> Result<Vec<f64>, String> {
        let u = self.deflection(supports, loads)?;
        Ok(self.bearing_node.iter().zip(supports).map(|(&i, k)| k * u[2 * i]).collect())
    }

    /// Static condensation (Guyan) onto the journals' deflections: the journal
    /// stiffness `K_r = K_jj - K_jo K_oo^-1 K_oj` ((N + 1) x (N + 1), N/m; its null space
    /// is the two rigid motions) and the load transfer `T = -K_oo^-1 K_oj` read as: a
    /// force `F` at node `i` loads journal `j` by `T_ij F` (`T[i][j]`, the deflection of
    /// node `i` when journal `j` moves by one and the others stay). The condensation is
    /// exact in statics: `K_r w_j = f_j + T^T f` gives the full beam's journal deflections.
    pub fn condensed(&self) -> Result<Condensed, String> {
        self.condensed_onto(&[])
    }

    /// [`Self::condensed`] onto the journals and the deflections of the nodes `extra` (the
    /// masters in that order: journals front to rear, then `extra`).
    pub fn condensed_onto(&self, extra: &[usize]) -> Result<Condensed, String> {
        let extra_dofs: Vec<usize> = extra.iter().map(|&i| 2 * i).collect();
        self.condensed_onto_dofs(&extra_dofs)
    }

    /// [`Self::condensed`] onto the journals' deflections and the degrees of freedom
    /// `extra_dofs` (`2 i` the deflection of node `i`, `2 i + 1` its slope; the masters
    /// in that order). The transfer's rows are the nodes' deflections.
    pub fn condensed_onto_dofs(&self, extra_dofs: &[usize]) -> Result<Condensed, String> {
        let n = 2 * self.nodes();
        let k = self.stiffness();
        let masters: Vec<usize> = self.bearing_node.iter().map(|&i| 2 * i).chain(extra_dofs.iter().copied()).collect();
        if let Some(d) = masters.iter().find(|&&d| d >= n) {
            return Err(format!("the crank beam has no degree of freedom {d} (it has {n})"));
        }
        let others: Vec<usize> = (0..n).filter(|d| !masters.contains(d)).collect();
        let mut koo = [[0.0; NB]; NB];
        for (a, &i) in others.iter().enumerate() {
            for (b, &j) in others.iter().enumerate() {
                koo[a][b] = k[i][j];
            }
        }
        let lu = LuK::factor(&koo, others.len()).map_err(|_| "singular crank beam between its journals".to_string())?;
        // column j of T: the other degrees of freedom when journal j moves by one
        let nm = masters.len();
        let mut t_dof = vec![vec![0.0; nm]; n];
        for (j, &m) in masters.iter().enumerate() {
            let mut rhs: VecK<NB> = [0.0; NB];
            for (a, &i) in others.iter().enumerate() {
                rhs[a] = -k[i][m];
            }
            let x = lu.solve(&rhs);
            for (a, &i) in others.iter().enumerate() {
                t_dof[i][j] = x[a];
            }
            t_dof[m][j] = 1.0;
        }
        let mut kr = vec![vec![0.0; nm]; nm];
        for (a, &i) in masters.iter().enumerate() {
            for b in 0..nm {
                kr[a][b] = (0..n).map(|d| k[i][d] * t_dof[d][b]).sum();
            }
        }
        let transfer = (0..self.nodes()).map(|i| t_dof[2 * i].clone()).collect();
        Ok(Condensed { stiffness: kr, transfer })
    }

    /// Deflection of each pin node under a unit force at each pin node with a spring of
    /// `support` N/m at every bearing (the pins' flexibility matrix, m/N).
    pub fn pin_flexibility(&self, support: f64) -> Result<Vec<Vec<f64>>, String> {
        let supports = vec![support; self.bearing_node.len()];
        self.pin_node
            .iter()
            .map(|&p| {
                let u = self.deflection(&supports, &[(p, 1.0)])?;
                Ok(self.pin_node.iter().map(|&q| u[2 * q]).collect())
            })
            .collect()
    }

    /// The first bending frequency (rad/s) on rigid supports (`support` N/m, stiff) with
    /// a mass `throw_mass` at each pin: `w^2 = 1 / lambda_max(D) / m` with `D` the pins'
    /// flexibility, by power iteration (`D` is symmetric positive definite). Lumping the
    /// throw's mass at its pin, mid-span, puts it where it deflects most, so this is
    /// below the distributed beam's frequency.
    pub fn first_mode_on_rigid_supports(&self, support: f64, throw_mass: f64) -> Result<f64, String> {
        if !(throw_mass > 0.0 && throw_mass.is_finite()) {
            return Err(format!("the throw mass of the crank beam's first mode is {throw_mass} kg (must be positive)"));
        }
        let d = self.pin_flexibility(support)?;
        let n = d.len();
        let mut x = vec![1.0; n];
        let mut lambda = 0.0;
        for _ in 0..500 {
            let y: Vec<f64> = (0..n).map(|i| (0..n).map(|j| d[i][j] * x[j]).sum()).collect();
            let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
            lambda = norm / x.iter().map(|v| v * v).sum::<f64>().sqrt();
            x = y.iter().map(|v| v / norm).collect();
        }
        Ok((1.0 / (lambda * throw_mass)).sqrt())
    }
}

/// Most interior main bearings (all but the outer two).
pub const MAX_INTERIOR: usize = MAX_BEARINGS - 2;
/// Most bending coordinates per plane: the interior journals and the flywheel.
pub const MAX_BENDING: usize = MAX_INTERIOR + 1;

/// The beam condensed onto the bending coordinates of the inline crank train
/// (docs/model.md section 4.10): the deflections, from the line through the outer
/// journals, of the interior journals and of the flywheel. `K_r` restricted to them (the
/// outer journals are on the rigid body's line by definition, so it is positive
/// definite), and the load transfer `T` of the pin nodes restricted to the same columns.
/// The flywheel is a coordinate of its own rather than a node that follows the journals
/// statically: on its overhang it has a bending mode of its own in the firing orders
/// (about 185 Hz on the E6 films), which condensing it out would stiffen to twice that.
/// The beam is isotropic, so one matrix serves both planes.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct BeamCoupling {
    /// Interior journals, `cylinders - 1`; the coordinates are these and the flywheel.
    pub interior: usize,
    /// `K_r` over the coordinates (interior journals front to rear, then the flywheel), N/m.
    pub stiffness: BendingMatrix,
    /// `T[pin c][k]`: throw `c`'s pin (and its segment's mass) deflects by this per unit
    /// deflection of coordinate `k`.
    pub pin: [[f64; MAX_BENDING]; MAX_CYLINDERS],
}

/// A symmetric matrix over the bending coordinates.
pub type BendingMatrix = [[f64; MAX_BENDING]; MAX_BENDING];

/// The condensed stiffness `kr` and the pins' rows of the transfer `t` restricted to the
/// first `n` coordinates, coordinate `k` being master `master(k)` of the condensation
/// (the one place [`BeamCoupling`] and [`TiltCoupling`] take their matrices from it).
fn restricted<const N: usize>(kr: &[Vec<f64>], t: &[Vec<f64>], pin_node: &[usize], n: usize, master: impl Fn(usize) -> usize) -> ([[f64; N]; N], [[f64; N]; MAX_CYLINDERS]) {
    let mut stiffness = [[0.0; N]; N];
    let mut pin = [[0.0; N]; MAX_CYLINDERS];
    for k in 0..n {
        for l in 0..n {
            stiffness[k][l] = kr[master(k)][master(l)];
        }
        for (row, &node) in pin.iter_mut().zip(pin_node) {
            row[k] = t[node][master(k)];
        }
    }
    (stiffness, pin)
}

impl BeamCoupling {
    /// The coupling of `beam` (built by [`CrankBeam::of`]).
    pub fn of(beam: &CrankBeam) -> Result<BeamCoupling, String> {
        let Condensed { stiffness: kr, transfer: t } = beam.condensed_onto(&[beam.flywheel_node])?;
        let interior = beam.bearing_node.len() - 2;
        // master of coordinate k: the interior journals 1 ..= interior, the flywheel after
        // the rear journal
        let master = |k: usize| if k < interior { k + 1 } else { interior + 2 };
        let (stiffness, pin) = restricted(&kr, &t, &beam.pin_node, interior + 1, master);
        Ok(BeamCoupling { interior, stiffness, pin })
    }

    /// Number of bending coordinates per plane: the interior journals and the flywheel.
    pub fn coordinates(&self) -> usize {
        self.interior + 1
    }

    /// The flywheel's coordinate.
    pub fn flywheel(&self) -> usize {
        self.interior
    }

    /// Elastic energy `sum over X, Y of d^T K d / 2` of the coordinates' deflections
    /// `d[k] = [x, y]`, J.
    pub fn energy(&self, d: &[[f64; 2]; MAX_BENDING]) -> f64 {
        let mut u = 0.0;
        for k in 0..self.coordinates() {
            for l in 0..self.coordinates() {
                u += 0.5 * self.stiffness[k][l] * (d[k][0] * d[l][0] + d[k][1] * d[l][1]);
            }
        }
        u
    }

    /// The condensed mass on the bending coordinates of one plane of a point mass
    /// `throw_mass` at every pin and `flywheel_mass` at the flywheel: `sum m T^T T` over
    /// the pins, the flywheel's on its own coordinate, kg.
    pub fn condensed_mass(&self, throw_mass: f64, flywheel_mass: f64) -> BendingMatrix {
        let mut m = [[0.0; MAX_BENDING]; MAX_BENDING];
        for row in self.pin.iter().take(self.interior + 1) {
            for k in 0..self.coordinates() {
                for l in 0..self.coordinates() {
                    m[k][l] += throw_mass * row[k] * row[l];
                }
            }
        }
        m[self.flywheel()][self.flywheel()] += flywheel_mass;
        m
    }

    /// The lowest natural frequency (rad/s) of the bending coordinates, `(K + k_s I) phi =
    /// w^2 M phi` for the mass matrix `mass`, the outer journals held and a spring `support`
    /// (N/m; 0: none) at each interior one, the flywheel free on its overhang: inverse
    /// iteration, `phi <- (K + k_s I)^-1 M phi`, to a Rayleigh quotient that no longer
    /// changes.
    pub fn first_frequency(&self, mass: &BendingMatrix, support: f64) -> Result<f64, String> {
        let n = self.coordinates();
        let mut k = self.stiffness;
        for (i, row) in k.iter_mut().enumerate().take(self.interior) {
            row[i] += support;
        }
        let lu = LuK::factor(&k, n).map_err(|_| "singular bending stiffness".to_string())?;
        let mat_vec = |a: &BendingMatrix, x: &[f64; MAX_BENDING]| {
            let mut y = [0.0; MAX_BENDING];
            for i in 0..n {
                y[i] = (0..n).map(|j| a[i][j] * x[j]).sum();
            }
            y
        };
        let dot = |a: &[f64; MAX_BENDING], b: &[f64; MAX_BENDING]| (0..n).map(|i| a[i] * b[i]).sum::<f64>();
        let mut x = [1.0; MAX_BENDING];
        let mut w2 = f64::INFINITY;
        for _ in 0..10_000 {
            let y = lu.solve(&mat_vec(mass, &x));
            let norm = dot(&y, &y).sqrt();
            x = y.map(|v| v / norm);
            let rayleigh = dot(&x, &mat_vec(&k, &x)) / dot(&x, &mat_vec(mass, &x));
            if (rayleigh - w2).abs() <= 1e-15 * rayleigh {
                return Ok(rayleigh.sqrt());
            }
            w2 = rayleigh;
        }
        Err("the bending frequency did not converge".into())
    }
}

/// Most coordinates per plane of the tilt analysis ([`TiltCoupling`]): the interior
/// journals, the flywheel's deflection and the flywheel's slope.
pub const MAX_TILT: usize = MAX_BENDING + 1;

/// A symmetric matrix over one plane's coordinates of [`TiltCoupling`].
pub type TiltMatrix = [[f64; MAX_TILT]; MAX_TILT];

/// The flywheel as a rigid disc on the shaft's overhang: what its tilt needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlywheelInertia {
    /// Mass, kg.
    pub mass: f64,
    /// Diametral (transverse) moment of inertia about its centre, kg m^2: what resists
    /// its tilt.
    pub diametral: f64,
    /// Polar moment of inertia about the crank axis, kg m^2: with the spin, its
    /// gyroscopic moment `J_p Omega` couples the two planes' tilt rates.
    pub polar: f64,
}

impl FlywheelInertia {
    /// The E6 flywheel (thesis Table 5.2, `e6_data::inertia::FLYWHEEL_MASS` and
    /// `FLYWHEEL_INERTIA`: `Ixx = Iyy` diametral, `Izz` polar).
    pub fn e6() -> FlywheelInertia {
        use e6_data::inertia::{FLYWHEEL_INERTIA, FLYWHEEL_MASS};
        FlywheelInertia { mass: FLYWHEEL_MASS, diametral: FLYWHEEL_INERTIA[0], polar: FLYWHEEL_INERTIA[2] }
    }

    /// Physical admissibility: mass positive, inertias finite and non-negative, and the
    /// polar moment at most twice the diametral one (the triangle inequality of a body
    /// symmetric about its axis, `Izz <= Ixx + Iyy`; equality is the thin disc). Errors
    /// name the parameter.
    pub fn validate(&self) -> Result<(), Inadmissible> {
        if !(self.mass > 0.0 && self.mass.is_finite()) {
            return Err(Inadmissible::new("flywheel_mass", self.mass, "must be positive"));
        }
        for (name, x) in [("flywheel_diametral_inertia", self.diametral), ("flywheel_polar_inertia", self.polar)] {
            if !(x >= 0.0 && x.is_finite()) {
                return Err(Inadmissible::new(name, x, "must be finite and >= 0"));
            }
        }
        if self.polar > 2.0 * self.diametral * (1.0 + 1e-9) {
            return Err(Inadmissible::new("flywheel_polar_inertia", self.polar, format!("exceeds twice the diametral inertia ({} kg m^2): no disc has it (triangle inequality)", self.diametral)));
        }
        Ok(())
    }
}

/// One whirl mode of the spinning bending crank ([`TiltCoupling::whirl`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Whirl {
    /// Natural frequency, rad/s (the eigenvalue's imaginary part, positive).
    pub frequency: f64,
    /// The eigenvalue's real part, 1/s: zero for the undamped system (a check of the
    /// solution, not a damping).
    pub growth: f64,
    /// Sense of the whirl, from -1 to 1: `2 sum Im(X_k conj(Y_k)) / sum (|X_k|^2 +
    /// |Y_k|^2)` over the mode's X and Y amplitudes (each coordinate times the square
    /// root of its mass, so that metres and radians weigh alike). +1 is a circular forward whirl (in
    /// the sense of the spin, X towards Y), -1 a circular backward one. Without spin
    /// the two senses share one frequency and any mix of them is a mode.
    pub direction: f64,
}

impl Whirl {
    /// Forward (in the sense of the spin).
    pub fn is_forward(&self) -> bool {
        self.direction > 0.0
    }
}

/// The bending crank condensed onto the interior journals' deflections and the
/// flywheel's deflection AND slope (docs/model.md section 4.10, "The flywheel's tilt"):
/// the free-vibration analysis of the flywheel's tilt on its overhang, its diametral
/// inertia on the slope and the gyroscopic moment of its spin coupling the two planes.
/// [`BeamCoupling`] is the same beam with the slope condensed out statically (the
/// flywheel's tilt without inertia). Coordinates of one plane: the interior journals
/// front to rear (deflection from the line through the outer journals, m), the
/// flywheel's deflection (m), its slope (rad); X and Y the same matrices. The slope of a
/// plane is the derivative of that plane's deflection along the crank axis (`dx/dz`,
/// `dy/dz`), so the X plane's slope turns the flywheel about +Y, the Y plane's about -X.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TiltCoupling {
    /// Interior journals, `cylinders - 1`.
    pub interior: usize,
    /// `K_r` over the coordinates, N/m, N, N m.
    pub stiffness: TiltMatrix,
    /// `T[pin c][k]`: throw `c`'s pin deflects by this per unit of coordinate `k`.
    pub pin: [[f64; MAX_TILT]; MAX_CYLINDERS],
}

impl TiltCoupling {
    /// The tilt coupling of `beam` (built by [`CrankBeam::of`]).
    pub fn of(beam: &CrankBeam) -> Result<TiltCoupling, String> {
        let f = beam.flywheel_node;
        let Condensed { stiffness: kr, transfer: t } = beam.condensed_onto_dofs(&[2 * f, 2 * f + 1])?;
        let interior = beam.bearing_node.len() - 2;
        // master of coordinate k: interior journals 1 ..= interior, then (after the rear
        // journal) the flywheel's deflection and its slope
        let master = |k: usize| if k < interior { k + 1 } else { k + 2 };
        let (stiffness, pin) = restricted(&kr, &t, &beam.pin_node, interior + 2, master);
        Ok(TiltCoupling { interior, stiffness, pin })
    }

    /// Coordinates per plane: interior journals, flywheel deflection, flywheel slope.
    pub fn coordinates(&self) -> usize {
        self.interior + 2
    }

    /// The flywheel's deflection coordinate.
    pub fn flywheel(&self) -> usize {
        self.interior
    }

    /// The flywheel's slope coordinate.
    pub fn flywheel_slope(&self) -> usize {
        self.interior + 1
    }

    /// The condensed mass of one plane: a point mass `throw_mass` at every pin (`sum m
    /// T^T T`), the flywheel's mass on its deflection and its diametral inertia on its
    /// slope (kg, kg m, kg m^2).
    pub fn condensed_mass(&self, throw_mass: f64, flywheel: &FlywheelInertia) -> TiltMatrix {
        let mut m = [[0.0; MAX_TILT]; MAX_TILT];
        for row in self.pin.iter().take(self.interior + 1) {
            for k in 0..self.coordinates() {
                for l in 0..self.coordinates() {
                    m[k][l] += throw_mass * row[k] * row[l];
                }
            }
        }
        m[self.flywheel()][self.flywheel()] += flywheel.mass;
        m[self.flywheel_slope()][self.flywheel_slope()] += flywheel.diametral;
        m
    }

    /// The whirl modes at the spin `spin` (rad/s, positive from X towards Y): `M q'' + G
    /// q' + (K + k_s) q = 0` over both planes' coordinates (X then Y), `mass` in each
    /// plane, a spring `support` (N/m; 0: none) at each interior journal, the outer
    /// journals held; `G` the gyroscopic moment of the flywheel's polar inertia `polar`,
    /// skew: `+J_p Omega` from the Y slope's rate into the X slope's equation, `-J_p
    /// Omega` from the X slope's rate into the Y slope's (the moment `dH/dt` of the
    /// spin's angular momentum `J_p Omega` as its axis tilts). First-order form `x' = A
    /// x`, `x = (q, q')`, its eigenvalues by the real Schur decomposition (nalgebra),
    /// each mode's sense from its eigenvector (inverse iteration at the eigenvalue).
    /// Returns one [`Whirl`] per eigenvalue of positive imaginary part, by frequency.
    pub fn whirl(&self, mass: &TiltMatrix, support: f64, polar: f64, spin: f64) -> Result<Vec<Whirl>, String> {
        use nalgebra::{Complex, DMatrix, DVector};
        let n = self.coordinates();
        if !(support >= 0.0 && support.is_finite()) {
            return Err(format!("the crank's whirl analysis needs a finite, non-negative film support ({support} N/m given)"));
        }
        if !(polar >= 0.0 && polar.is_finite()) {
            return Err(format!("the crank's whirl analysis needs a finite, non-negative polar inertia ({polar} kg m^2 given)"));
        }
        if !spin.is_finite() {
            return Err(format!("the crank's whirl analysis needs a finite spin ({spin} rad/s given)"));
        }
        if mass.iter().take(n).flat_map(|r| r.iter().take(n)).any(|x| !x.is_finite()) {
            return Err("the crank's whirl analysis needs a finite mass matrix".into());
        }
        let mut k = self.stiffness;
        for (i, row) in k.iter_mut().enumerate().take(self.interior) {
            row[i] += support;
        }
        let lu = LuK::factor(mass, n).map_err(|_| "the crank's bending mass matrix is singular (a coordinate without mass: give the flywheel a diametral inertia)".to_string())?;
        // M^-1 K and M^-1 G per plane: columns of the solves
        let solve = |col: [f64; MAX_TILT]| lu.solve(&col);
        let mut m_inv_k = [[0.0; MAX_TILT]; MAX_TILT];
        let mut m_inv_e = [[0.0; MAX_TILT]; MAX_TILT]; // M^-1 e_slope e_slope^T
        for j in 0..n {
            let x = solve(std::array::from_fn(|i| k[i][j]));
            for i in 0..n {
                m_inv_k[i][j] = x[i];
            }
        }
        let s = self.flywheel_slope();
        let x = solve(std::array::from_fn(|i| if i == s { 1.0 } else { 0.0 }));
        for i in 0..n {
            m_inv_e[i][s] = x[i];
        }
        let g = polar * spin;
        // x = (q_X, q_Y, q_X', q_Y'); q'' = -M^-1 K q - M^-1 G q'
        let mut a = DMatrix::<f64>::zeros(4 * n, 4 * n);
        for i in 0..2 * n {
            a[(i, 2 * n + i)] = 1.0;
        }
        for plane in 0..2 {
            let (r, c) = (2 * n + plane * n, plane * n);
            for i in 0..n {
                for j in 0..n {
                    a[(r + i, c + j)] = -m_inv_k[i][j];
                }
            }
        }
        // G: X slope row <- +g Y slope rate; Y slope row <- -g X slope rate
        for i in 0..n {
            a[(2 * n + i, 2 * n + n + s)] = -g * m_inv_e[i][s];
            a[(2 * n + n + i, 2 * n + s)] = g * m_inv_e[i][s];
        }
        // balance by a similarity (same eigenvalues): each coordinate by the square root
        // of its mass (metres and radians alike become sqrt(kg) m), the rates by a
        // reference frequency, so that the Schur solver sees entries of one size
        let rate = (0..n).map(|i| m_inv_k[i][i]).fold(0.0f64, f64::max).sqrt().max(f64::MIN_POSITIVE);
        let scale = |i: usize| {
            let d = mass[i % n][i % n].abs().sqrt().max(f64::MIN_POSITIVE);
            if i < 2 * n { d } else { d / rate }
        };
        let a = DMatrix::<f64>::from_fn(4 * n, 4 * n, |i, j| a[(i, j)] * scale(i) / scale(j));
        let schur = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 100_000).ok_or("the crank's whirl eigenvalues did not converge")?;
        let lambdas = schur.complex_eigenvalues();
        let ac = a.map(|v| Complex::new(v, 0.0));
        let mut whirls = Vec::new();
        for lambda in lambdas.iter().filter(|l| l.im > 0.0) {
            // inverse iteration just beside the eigenvalue: the eigenvector
            let shift = lambda * Complex::new(1.0 + 1e-9, 1e-9);
            let shifted = &ac - DMatrix::<Complex<f64>>::identity(4 * n, 4 * n) * shift;
            let lu = shifted.lu();
            let mut v = DVector::<Complex<f64>>::from_fn(4 * n, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.3));
            for _ in 0..3 {
                v = lu.solve(&v).ok_or("the crank's whirl eigenvector could not be found")?;
                let norm = v.norm();
                v /= Complex::new(norm, 0.0);
            }
            let (mut cross, mut amplitude) = (0.0, 0.0);
            for i in 0..n {
                let (x, y) = (v[i], v[n + i]);
                cross += (x * y.conj()).im;
                amplitude += x.norm_sqr() + y.norm_sqr();
            }
            whirls.push(Whirl { frequency: lambda.im, growth: lambda.re, direction: 2.0 * cross / amplitude });
        }
        whirls.sort_by(|p, q| p.frequency.total_cmp(&q.frequency));
        Ok(whirls)
    }

    /// The steady response to a harmonic force along Y: `force` the generalised forces on
    /// one plane's coordinates (N on the deflections, N m on the slope: `T^T` of the nodal
    /// forces), acting as `force cos(w t)` along Y at `frequency` w (rad/s); the
    /// spin, `mass`, `support` and `polar` as in [`Self::whirl`]. Solves `(K + k_s - w^2 M +
    /// i w G) Q = F` over both planes (complex LU), so that coordinate `k` moves as
    /// `Re(Q e^{i w t})` along X (`[k][0]`) and Y (`[k][1]`): the gyroscopic moment turns
    /// a force along one axis into an elliptical whirl. An error at a natural frequency.
    pub fn forced_response(&self, mass: &TiltMatrix, support: f64, polar: f64, spin: f64, frequency: f64, force: &[f64; MAX_TILT]) -> Result<Vec<[nalgebra::Complex<f64>; 2]>, String> {
        use nalgebra::{Complex, DMatrix, DVector};
        let n = self.coordinates();
        let admissible = support >= 0.0 && support.is_finite() && polar >= 0.0 && polar.is_finite() && spin.is_finite() && frequency.is_finite();
        if !admissible {
            return Err(format!("the crank's forced response needs a finite, non-negative film support and polar inertia and a finite spin and frequency ({support} N/m, {polar} kg m^2, {spin} rad/s, {frequency} rad/s given)"));
        }
        if force.iter().take(n).chain(mass.iter().take(n).flat_map(|r| r.iter().take(n))).any(|x| !x.is_finite()) {
            return Err("the crank's forced response needs a finite mass matrix and force".into());
        }
        let (w, g, s) = (frequency, polar * spin, self.flywheel_slope());
        let mut a = DMatrix::<Complex<f64>>::zeros(2 * n, 2 * n);
        for plane in 0..2 {
            for i in 0..n {
                for j in 0..n {
                    let film = if i == j && i < self.interior { support } else { 0.0 };
                    a[(plane * n + i, plane * n + j)] = Complex::new(self.stiffness[i][j] + film - w * w * mass[i][j], 0.0);
                }
            }
        }
        // i w G: X slope row <- +g Y slope rate, Y slope row <- -g X slope rate
        a[(s, n + s)] = Complex::new(0.0, w * g);
        a[(n + s, s)] = Complex::new(0.0, -w * g);
        let f = DVector::<Complex<f64>>::from_fn(2 * n, |i, _| if i >= n { Complex::new(force[i - n], 0.0) } else { Complex::new(0.0, 0.0) });
        let q = a.lu().solve(&f).ok_or_else(|| format!("the crank is forced at one of its natural frequencies ({frequency} rad/s): no steady response"))?;
        if q.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(format!("the crank is forced at one of its natural frequencies ({frequency} rad/s): no steady response"));
        }
        Ok((0..n).map(|k| [q[k], q[n + k]]).collect())
    }
}

/// The beam as the inline crank train's equations of motion take it ([`super::inline`],
/// `crankshaft_bending`): with the flywheel's tilt ([`TiltCoupling`], the default) or with
/// its slope condensed out statically ([`BeamCoupling`]). Per plane the coordinates are the
/// interior journals, the flywheel's deflection and, with the tilt, the flywheel's slope.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub enum CrankCoupling {
    /// The flywheel's slope condensed out (no rotary inertia on it).
    Deflection(BeamCoupling),
    /// The flywheel's slope a coordinate.
    Tilt(TiltCoupling),
}

impl CrankCoupling {
    /// The coupling of `beam`, with the flywheel's slope as a coordinate if `tilt`.
    pub fn of(beam: &CrankBeam, tilt: bool) -> Result<CrankCoupling, String> {
        Ok(if tilt { CrankCoupling::Tilt(TiltCoupling::of(beam)?) } else { CrankCoupling::Deflection(BeamCoupling::of(beam)?) })
    }

    /// Interior journals.
    pub fn interior(&self) -> usize {
        match self {
            CrankCoupling::Deflection(b) => b.interior,
            CrankCoupling::Tilt(t) => t.interior,
        }
    }

    /// Coordinates per plane.
    pub fn coordinates(&self) -> usize {
        match self {
            CrankCoupling::Deflection(b) => b.coordinates(),
            CrankCoupling::Tilt(t) => t.coordinates(),
        }
    }

    /// The flywheel's deflection coordinate.
    pub fn flywheel(&self) -> usize {
        self.interior()
    }

    /// The flywheel's slope coordinate (`None` without the tilt).
    pub fn flywheel_slope(&self) -> Option<usize> {
        match self {
            CrankCoupling::Deflection(_) => None,
            CrankCoupling::Tilt(t) => Some(t.flywheel_slope()),
        }
    }

    /// `K_r[k][l]` over the coordinates (N/m, N, N m).
    pub fn stiffness(&self, k: usize, l: usize) -> f64 {
        match self {
            CrankCoupling::Deflection(b) => b.stiffness[k][l],
            CrankCoupling::Tilt(t) => t.stiffness[k][l],
        }
    }

    /// Throw `c`'s pin deflects by `pin(c)[k]` per unit of coordinate `k` (entries beyond
    /// [`Self::coordinates`] 0).
    pub fn pin(&self, c: usize) -> [f64; MAX_TILT] {
        match self {
            CrankCoupling::Deflection(b) => std::array::from_fn(|k| if k < MAX_BENDING { b.pin[c][k] } else { 0.0 }),
            CrankCoupling::Tilt(t) => t.pin[c],
        }
    }

    /// Elastic energy `sum over X, Y of q^T K q / 2` of the coordinates `q[k] = [x, y]`, J.
    pub fn energy(&self, q: &[[f64; 2]; MAX_TILT]) -> f64 {
        let n = self.coordinates();
        let mut u = 0.0;
        for k in 0..n {
            for l in 0..n {
                u += 0.5 * self.stiffness(k, l) * (q[k][0] * q[l][0] + q[k][1] * q[l][1]);
            }
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn i4() -> Inline {
        Inline::e6(4, &e6_data::inline::I4_THROWS_DEG, &e6_data::inline::I4_FIRING_ORDER)
    }

    /// The generalised three-moment equation (Clapeyron; e.g. Timoshenko, Strength of
    /// Materials vol. 1, sec. 52, with the flexibility integrals for a span of varying
    /// section): supports at `zs`, `EI(z)` piecewise constant on the breakpoints
    /// `sections` `(z_start, EI)`, point loads `(z, P)` (downwards positive) in the spans
    /// and on an overhang beyond the last support. Written by the force method: the
    /// redundants are the support moments `M_1 .. M_{n-1}` (`M_0 = 0` at the free front
    /// end, `M_n` the overhang's cantilever moment), slope continuity at each inner
    /// support gives
    /// `M_{i-1} f_LR(i) + M_i (f_RR(i) + f_LL(i+1)) + M_{i+1} f_LR(i+1) = -(g_R(i) + g_L(i+1))`
    /// with `f_ab = int m_a m_b / EI`, `g_a = int M_0 m_a / EI` over the span (`m_L`,
    /// `m_R` the unit end-moment diagrams, `M_0` the simply supported span's moment),
    /// integrated exactly by Simpson's rule between breakpoints (the integrands are
    /// quadratic there). Returns the support reactions.
    fn clapeyron(zs: &[f64], sections: &[(f64, f64)], loads: &[(f64, f64)]) -> Vec<f64> {
        let n = zs.len() - 1; // spans
        let ei_at = |z: f64| sections.iter().rev().find(|s| z >= s.0 - 1e-15).map(|s| s.1).unwrap_or(sections[0].1);
        let span_loads = |i: usize| loads.iter().filter(|l| l.0 > zs[i] && l.0 < zs[i + 1]).copied().collect::<Vec<_>>();
        // simply supported moment of span i at z (sagging positive)
        let m0 = |i: usize, z: f64| {
            let (a, l) = (zs[i], zs[i + 1] - zs[i]);
            span_loads(i).iter().map(|&(zp, p)| {
                let (x, xp) = (z - a, zp - a);
                if x <= xp { p * (l - xp) * x / l } else { p * xp * (l - x) / l }
            }).sum::<f64>()
        };
        // integrate f over span i exactly for piecewise quadratics: Simpson between breakpoints
        let integrate = |i: usize, f: &dyn Fn(f64) -> f64| {
            let mut pts: Vec<f64> = vec![zs[i], zs[i + 1]];
            pts.extend(sections.iter().map(|s| s.0).filter(|&z| z > zs[i] && z < zs[i + 1]));
            pts.extend(span_loads(i).iter().map(|l| l.0));
            pts.sort_by(f64::total_cmp);
            pts.windows(2).map(|w| {
                let (a, b) = (w[0], w[1]);
                let m = 0.5 * (a + b);
                let e = ei_at(m);
                (b - a) / 6.0 * (f(a) + 4.0 * f(m) + f(b)) / e
            }).sum::<f64>()
        };
        let ml = |i: usize, z: f64| (zs[i + 1] - z) / (zs[i + 1] - zs[i]);
        let mr = |i: usize, z: f64| (z - zs[i]) / (zs[i + 1] - zs[i]);
        let f_ll = |i: usize| integrate(i, &|z| ml(i, z) * ml(i, z));
        let f_lr = |i: usize| integrate(i, &|z| ml(i, z) * mr(i, z));
        let f_rr = |i: usize| integrate(i, &|z| mr(i, z) * mr(i, z));
        let g_l = |i: usize| integrate(i, &|z| m0(i, z) * ml(i, z));
        let g_r = |i: usize| integrate(i, &|z| m0(i, z) * mr(i, z));
        // the overhang's moment at the last support (hogging: negative)
        let m_last: f64 = -loads.iter().filter(|l| l.0 > zs[n]).map(|l| l.1 * (l.0 - zs[n])).sum::<f64>();
        // unknowns M_1 .. M_{n-1}: tridiagonal, solved by Gaussian elimination
        let k = n - 1;
        let mut a = vec![vec![0.0; k + 1]; k];
        for r in 0..k {
            let i = r + 1; // support index
            if r > 0 {
                a[r][r - 1] = f_lr(i - 1);
            }
            a[r][r] = f_rr(i - 1) + f_ll(i);
            let mut rhs = -(g_r(i - 1) + g_l(i));
            if r + 1 < k {
                a[r][r + 1] = f_lr(i);
            } else {
                rhs -= m_last * f_lr(i);
            }
            a[r][k] = rhs;
        }
        for c in 0..k {
            for r in c + 1..k {
                let f = a[r][c] / a[c][c];
                for j in c..=k {
                    a[r][j] -= f * a[c][j];
                }
            }
        }
        let mut m = vec![0.0; n + 1];
        m[n] = m_last;
        for r in (0..k).rev() {
            let s: f64 = (r + 1..k).map(|j| a[r][j] * m[j + 1]).sum();
            m[r + 1] = (a[r][k] - s) / a[r][r];
        }
        // reactions: each span's simple-support reactions plus (M_right - M_left) / L
        let mut react = vec![0.0; n + 1];
        for i in 0..n {
            let l = zs[i + 1] - zs[i];
            for (zp, p) in span_loads(i) {
                react[i] += p * (zs[i + 1] - zp) / l;
                react[i + 1] += p * (zp - zs[i]) / l;
            }
            react[i] += (m[i + 1] - m[i]) / l;
            react[i + 1] -= (m[i + 1] - m[i]) / l;
        }
        react[n] += loads.iter().filter(|l| l.0 > zs[n]).map(|l| l.1).sum::<f64>();
        react
    }

    /// Stiff supports: 1e13 N/m, four orders above the beam's span stiffness (about
    /// 48 E I / L^3 = 2e9 N/m).
    const STIFF: f64 = 1e13;

    #[test]
    fn a_uniform_beam_on_stiff_supports_has_the_textbook_continuous_beam_reactions() {
        // Independent value: four equal spans, a load P at each mid-span, uniform EI: the
        // three-moment equation by hand, M_0 = M_4 = 0, M_1 = M_3 = -9 P L / 56,
        // M_2 = -3 P L / 28, so the reactions are 19/56, 17/14, 25/28, 17/14, 19/56 of P
        // (0.339, 1.214, 0.893 P: the tabulated continuous-beam coefficients). The crank
        // beam with every section the journal's and no flywheel load.
        let e = i4();
        let mut beam = CrankBeam::of(&e, &BeamSections::e6()).unwrap();
        let [ej, _, _] = BeamSections::e6().stiffness();
        beam.ei.iter_mut().for_each(|x| *x = ej);
        let p = 1000.0;
        let loads: Vec<NodeLoad> = beam.pin_node.iter().map(|&i| (i, p)).collect();
        let r = beam.bearing_loads(&[STIFF; 5], &loads).unwrap();
        let hand = [19.0 / 56.0, 17.0 / 14.0, 25.0 / 28.0, 17.0 / 14.0, 19.0 / 56.0];
        for (j, (rj, h)) in r.iter().zip(hand).enumerate() {
            // measured: 4.7e-5 at most (the supports' 1e13 N/m yield by 1e-10 m): bound 1.4e-4
            assert!((rj / (h * p) - 1.0).abs() < 1.4e-4, "bearing {}: {rj} N against {} N", j + 1, h * p);
        }
    }

    #[test]
    fn the_e6_beam_on_stiff_supports_has_clapeyrons_reactions() {
        // Independent value: the generalised three-moment equation (force method, above)
        // for the E6 inline-4's sections (journal, web, pin by span) with the throws'
        // static loads: at each pin the weight of the crankshaft segment, the rod and the
        // piston (14.96 + 2.01 + 0.45 kg) and the mean gas force (7,778 N / 4, the shipped
        // run's), at the flywheel its weight (85.23 kg) on the 110 mm overhang.
        let e = i4();
        let s = BeamSections::e6();
        let beam = CrankBeam::of(&e, &s).unwrap();
        let g = 9.81;
        let throw = (14.96 + 2.01 + 0.45) * g + 7778.0 / 4.0;
        let flywheel = 85.23 * g;
        let mut loads: Vec<NodeLoad> = beam.pin_node.iter().map(|&i| (i, throw)).collect();
        loads.push((beam.flywheel_node, flywheel));
        let r = beam.bearing_loads(&[STIFF; 5], &loads).unwrap();
        let zs: Vec<f64> = (0..5).map(|j| e.bearing_z(j)).collect();
        // the sections' E I by hand: 205 GPa x pi D^4 / 64 for the 60 mm journal and the
        // 50 mm pin, 205 GPa x 110.5625 mm x (70 mm)^3 / 12 for the web
        let pi = std::f64::consts::PI;
        let (ej, ep, ew) = (205e9 * pi * 0.06f64.powi(4) / 64.0, 205e9 * pi * 0.05f64.powi(4) / 64.0, 205e9 * 0.1105625 * 0.07f64.powi(3) / 12.0);
        let mut sections = vec![(zs[0], ej)];
        for c in 0..4 {
            let zc = e.throw_z(c);
            let (hp, h) = (0.5 * s.pin_length, s.web_thickness);
            sections.extend([(zc - hp - h, ew), (zc - hp, ep), (zc + hp, ew), (zc + hp + h, ej)]);
        }
        let pin_loads: Vec<(f64, f64)> = (0..4).map(|c| (e.throw_z(c), throw)).chain([(e.flywheel_z(), flywheel)]).collect();
        let hand = clapeyron(&zs, &sections, &pin_loads);
        let total: f64 = hand.iter().sum();
        assert!((total - (4.0 * throw + flywheel)).abs() < 1e-9 * total, "{total}");
        for (j, (rj, h)) in r.iter().zip(&hand).enumerate() {
            // measured: 2.8e-5 at most (the supports' yield): bound 8e-5 (the issue asks 1-2 %)
            assert!((rj / h - 1.0).abs() < 8e-5, "bearing {}: {rj} N against Clapeyron's {h} N", j + 1);
        }
        // and not the rigid shaft's shares: the continuous beam loads bearing 2 more than
        // bearing 1 (the shipped rigid run's mean vertical loads: bearing 1 1,698 N, bearing 2 1,511 N)
        assert!(r[1] > 1.5 * r[0], "{r:?}");
    }

    #[test]
    fn on_soft_supports_the_beam_shares_its_load_as_a_rigid_shaft() {
        // Independent value: a rigid shaft on equal springs k deflects linearly,
        // w_j = a + b z_j, so its reactions R_j = k (a + b z_j) are fixed by the force and
        // moment balance alone. With supports 1e4 N/m, five orders below the beam's span
        // stiffness, the beam bends by 1e-5 of its rigid displacement.
        let e = i4();
        let beam = CrankBeam::of(&e, &BeamSections::e6()).unwrap();
        let loads: Vec<NodeLoad> = beam.pin_node.iter().map(|&i| (i, 1000.0)).chain([(beam.flywheel_node, 800.0)]).collect();
        let r = beam.bearing_loads(&[1e4; 5], &loads).unwrap();
        let zs: Vec<f64> = (0..5).map(|j| e.bearing_z(j)).collect();
        let zl: Vec<(f64, f64)> = (0..4).map(|c| (e.throw_z(c), 1000.0)).chain([(e.flywheel_z(), 800.0)]).collect();
        let (f, m): (f64, f64) = (zl.iter().map(|l| l.1).sum(), zl.iter().map(|l| l.1 * l.0).sum());
        // sum (a + b z_j) = F / k, sum (a + b z_j) z_j = M / k
        let (s0, s1, s2) = (5.0, zs.iter().sum::<f64>(), zs.iter().map(|z| z * z).sum::<f64>());
        let det = s0 * s2 - s1 * s1;
        let (a, b) = ((f * s2 - m * s1) / det, (s0 * m - s1 * f) / det);
        for (j, rj) in r.iter().enumerate() {
            let hand = a + b * zs[j];
            // measured: 2.6e-5 at most (the beam's own bending): bound 8e-5
            assert!((rj / hand - 1.0).abs() < 8e-5, "bearing {}: {rj} N against {hand} N", j + 1);
        }
    }

    #[test]
    fn static_condensation_onto_the_journals_is_exact_and_keeps_the_rigid_motions() {
        // Properties of Guyan's reduction: the condensed stiffness has the two rigid
        // motions (translation, rotation about any point) as its null space, and with
        // supports on the journals it gives the full beam's journal deflections exactly
        let e = i4();
        let beam = CrankBeam::of(&e, &BeamSections::e6()).unwrap();
        let Condensed { stiffness: kr, transfer: t } = beam.condensed().unwrap();
        let zs: Vec<f64> = beam.bearing_node.iter().map(|&i| beam.z[i]).collect();
        let scale = kr.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        for row in &kr {
            let (t0, t1): (f64, f64) = (row.iter().sum(), row.iter().zip(&zs).map(|(k, z)| k * z).sum());
            // measured: 3.7e-13 of the largest entry at most (round-off): bound 1.2e-12
            assert!(t0.abs() < 1.2e-12 * scale && t1.abs() < 1.2e-12 * scale, "{t0} {t1} of {scale}");
        }
        let supports = [3e8, 5e8, 4e8, 6e8, 2e8];
        let loads: Vec<NodeLoad> = beam.pin_node.iter().enumerate().map(|(c, &i)| (i, 1000.0 * (c as f64 + 1.0))).chain([(beam.flywheel_node, 800.0)]).collect();
        let full = beam.deflection(&supports, &loads).unwrap();
        // (K_r + K_s) w = T^T f
        let nm = zs.len();
        let mut a = [[0.0; NB]; NB];
        let mut f = [0.0; NB];
        for i in 0..nm {
            for j in 0..nm {
                a[i][j] = kr[i][j] + if i == j { supports[i] } else { 0.0 };
            }
            f[i] = loads.iter().map(|&(node, p)| t[node][i] * p).sum();
        }
        let w = LuK::factor(&a, nm).unwrap().solve(&f);
        for j in 0..nm {
            let wf = full[2 * beam.bearing_node[j]];
            // measured: 2.5e-12 at most (round-off): bound 7.5e-12
            assert!((w[j] / wf - 1.0).abs() < 7.5e-12, "journal {}: {} against {wf}", j + 1, w[j]);
        }
    }

    #[test]
    fn the_first_bending_mode_lies_far_above_the_firing_orders() {
        // Independent value: on rigid supports with equal spans and equal masses m at the
        // pins, the lowest mode is the alternating one (neighbouring spans swing opposite,
        // no moment at the supports), so each span is simply supported and w^2 = k / m with
        // the span's central stiffness by the unit-load method, 1 / k = (1 / 2) int_0^{L/2}
        // x^2 / EI dx over half a span: journal 0-26 mm (EI 1.3041e5), web 26-52 mm
        // (6.4797e5), pin 52-70 mm (6.2898e4 N m^2); m = 14.96 + 2.01 + 0.45 kg (segment,
        // rod, piston), so k = 1.694e9 N/m and 1,569 Hz. That is 4.4 times order 12 at
        // 1800 rpm (360 Hz), 8.7 times order 6: the dynamic amplification 1 / (1 - (f /
        // f_1)^2) is 1.3 % at order 6 and 5.6 % at order 12, where the gas force has little
        // left; quasi-static bending is the right model for the firing orders.
        let e = i4();
        let beam = CrankBeam::of(&e, &BeamSections::e6()).unwrap();
        let m = 14.96 + 2.01 + 0.45;
        let f = beam.first_mode_on_rigid_supports(STIFF, m).unwrap() / (2.0 * std::f64::consts::PI);
        let (ej, ew, ep) = (205e9 * std::f64::consts::PI * 0.06f64.powi(4) / 64.0, 205e9 * 0.1105625 * 0.07f64.powi(3) / 12.0, 205e9 * std::f64::consts::PI * 0.05f64.powi(4) / 64.0);
        let third = |a: f64, b: f64| (b * b * b - a * a * a) / 3.0;
        let flex = 0.5 * (third(0.0, 0.026) / ej + third(0.026, 0.052) / ew + third(0.052, 0.070) / ep);
        let hand = (1.0 / (flex * m)).sqrt() / (2.0 * std::f64::consts::PI);
        // measured: 1,569.28 Hz against 1,569.29 Hz by hand (1.1e-5: the stiff supports'
        // 1e13 N/m yield at the end bearings): bound 3e-5; and above 4 times order 12
        assert!((f / hand - 1.0).abs() < 3e-5, "{f} Hz against {hand} Hz");
        assert!(f > 4.0 * 360.0, "{f} Hz");
    }

    #[test]
    fn the_bending_coordinates_first_mode_is_the_lumped_beams_on_its_outer_journals() {
        // Independent value: a uniform beam (the journal's E I throughout) simply supported
        // at the outer journals, L = 4 x 140 mm, with equal masses m at the four pins
        // (mid-span, 70, 210, 350, 490 mm from the front journal) and the interior journals
        // free: its flexibility by the closed form of a simply supported beam under a point
        // load (Roark, Formulas for Stress and Strain, table 8.1 case 1e), w(x) = P b x (L^2 -
        // b^2 - x^2) / (6 E I L) for x <= a, and the exact frequency of the four lumped
        // masses from it, w^2 = 1 / (m lambda_max(D)) by power iteration. The bending
        // coordinates are Guyan's reduction of that beam onto the three interior journals,
        // a Rayleigh-Ritz approximation with the static shapes of unit journal deflections,
        // so their frequency lies a little above.
        let e = i4();
        let mut beam = CrankBeam::of(&e, &BeamSections::e6()).unwrap();
        let [ej, _, _] = BeamSections::e6().stiffness();
        beam.ei.iter_mut().for_each(|x| *x = ej);
        let m = 17.42;
        let coupling = BeamCoupling::of(&beam).unwrap();
        let w = coupling.first_frequency(&coupling.condensed_mass(m, 0.0), 0.0).unwrap();
        let ei = 205e9 * std::f64::consts::PI * 0.06f64.powi(4) / 64.0;
        let l = 0.56;
        let x = [0.07, 0.21, 0.35, 0.49];
        let deflection = |xi: f64, a: f64| {
            let (xi, a) = if xi <= a { (xi, a) } else { (l - xi, l - a) };
            let b = l - a;
            b * xi * (l * l - b * b - xi * xi) / (6.0 * ei * l)
        };
        let d: Vec<Vec<f64>> = x.iter().map(|&xi| x.iter().map(|&a| deflection(xi, a)).collect()).collect();
        let mut v = vec![1.0; 4];
        let mut lambda = 0.0;
        for _ in 0..200 {
            let y: Vec<f64> = (0..4).map(|i| (0..4).map(|j| d[i][j] * v[j]).sum()).collect();
            let norm = y.iter().map(|a| a * a).sum::<f64>().sqrt();
            lambda = norm / v.iter().map(|a| a * a).sum::<f64>().sqrt();
            v = y.iter().map(|a| a / norm).collect();
        }
        let exact = (1.0 / (m * lambda)).sqrt();
        eprintln!("uniform beam on its outer journals: bending coordinates {} Hz, lumped beam {} Hz", w / (2.0 * std::f64::consts::PI), exact / (2.0 * std::f64::consts::PI));
        // measured: 162.30 Hz against 162.11 Hz (+1.14e-3, above as Rayleigh-Ritz must be):
        // bound 3.5e-3
        assert!(w >= exact * (1.0 - 1e-12) && w / exact - 1.0 < 3.5e-3, "{w} against {exact} rad/s");
        // The E6 beam (its sections, the throws' 17.42 kg and the flywheel's 85.23 kg on its
        // overhang): the first mode of the bending coordinates without films and on films of
        // 5e8 N/m at the interior journals (the secant of the bending run's bearing 3: 2,042
        // N at 4.04 um), the outer journals held
        let e6_beam = CrankBeam::of(&e, &BeamSections::e6()).unwrap();
        let e6 = BeamCoupling::of(&e6_beam).unwrap();
        let mass = e6.condensed_mass(m, 85.23);
        let (free, films) = (e6.first_frequency(&mass, 0.0).unwrap(), e6.first_frequency(&mass, 5e8).unwrap());
        // against the full beam's five lumped masses (pins and flywheel) on the outer
        // journals (and the films), w^2 = 1 / lambda_max(M^1/2 D M^1/2), D by the beam's
        // own statics
        let nodes: Vec<(usize, f64)> = e6_beam.pin_node.iter().map(|&i| (i, m)).chain([(e6_beam.flywheel_node, 85.23)]).collect();
        let lumped = |film: f64| {
            let supports = [STIFF, film, film, film, STIFF];
            let d: Vec<Vec<f64>> = nodes.iter().map(|&(i, mi)| {
                let u = e6_beam.deflection(&supports, &[(i, 1.0)]).unwrap();
                nodes.iter().map(|&(k, mk)| (mi * mk).sqrt() * u[2 * k]).collect()
            }).collect();
            let mut v = vec![1.0; nodes.len()];
            let mut lambda = 0.0;
            for _ in 0..2000 {
                let y: Vec<f64> = (0..v.len()).map(|i| (0..v.len()).map(|j| d[i][j] * v[j]).sum()).collect();
                let norm = y.iter().map(|a| a * a).sum::<f64>().sqrt();
                lambda = norm / v.iter().map(|a| a * a).sum::<f64>().sqrt();
                v = y.iter().map(|a| a / norm).collect();
            }
            (1.0 / lambda).sqrt()
        };
        let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
        let (lumped_free, lumped_films) = (lumped(0.0), lumped(5e8));
        eprintln!("E6 bending coordinates: {} Hz without films (lumped beam {} Hz), {} Hz on 5e8 N/m (lumped {} Hz)", hz(free), hz(lumped_free), hz(films), hz(lumped_films));
        // measured: 103.74 Hz against 103.72 Hz (+1.9e-4) without films, 184.62 Hz against
        // 184.61 Hz (+5.0e-5) on the films: bounds 6e-4 and 1.5e-4. (With the flywheel
        // condensed out as a node that follows the journals, 378 Hz on the films: twice.)
        // On rigid supports the pins' own mode, 1.57 kHz (above), is what the condensation
        // leaves out: the pins follow their journals statically, which holds well below it.
        for (w, lumped) in [(free, lumped_free), (films, lumped_films)] {
            assert!(w >= lumped * (1.0 - 1e-9) && w / lumped - 1.0 < if lumped == lumped_free { 6e-4 } else { 1.5e-4 }, "{} Hz against {} Hz", hz(w), hz(lumped));
        }
        assert!((hz(films) - 184.6).abs() < 0.5, "{}", hz(films));
    }

    /// The positive roots of `f` on (0, w_max) by a fine logarithmic scan and bisection.
    fn positive_roots(f: &dyn Fn(f64) -> f64, w_max: f64) -> Vec<f64> {
        let mut roots = Vec::new();
        let steps = 200_000;
        let grid = |i: usize| 1e-3 * (w_max / 1e-3f64).powf(i as f64 / steps as f64);
        for i in 0..steps {
            let (mut a, mut b) = (grid(i), grid(i + 1));
            if f(a).signum() == f(b).signum() {
                continue;
            }
            for _ in 0..200 {
                let c = 0.5 * (a + b);
                if f(c).signum() == f(a).signum() { a = c } else { b = c }
            }
            roots.push(0.5 * (a + b));
        }
        roots
    }

    /// A uniform shaft on two rigid supports `span` apart with the disc on an overhang
    /// `overhang` beyond the second: three nodes, no throws.
    fn overhung_shaft(span: f64, overhang: f64, ei: f64) -> CrankBeam {
        CrankBeam { z: vec![0.0, span, span + overhang], ei: vec![ei, ei], bearing_node: vec![0, 1], pin_node: vec![], flywheel_node: 2 }
    }

    #[test]
    fn an_overhung_disc_whirls_as_the_classical_gyroscopic_rotor() {
        // Independent value: a massless uniform shaft simply supported at 0 and a, the disc
        // (m, J_d, J_p) at the end of the overhang L beyond the second support. The tip's
        // flexibility by hand (unit-load method: the overhang as a cantilever plus the
        // span's end rotation M a / 3EI under the support moment; e.g. Roark table 8.1
        // case 1b with an end moment): deflection per force L^2 (L + a) / 3EI, slope per
        // force = deflection per moment L^2 / 2EI + L a / 3EI, slope per moment L / EI +
        // a / 3EI. With a = 0 it is the cantilever's [L^3/3EI, L^2/2EI; L^2/2EI, L/EI].
        // The whirl frequencies of the classical gyroscopic rotor (e.g. Genta, Dynamics
        // of Rotating Systems, sec. 4.5; Lalanne & Ferraris ch. 2): per sense, with the
        // stiffness K = F^-1, the characteristic polynomial
        //   (k11 - m w^2) (k22 - J_d w^2 + s J_p Omega w) - k12^2 = 0,
        // s = +1 forward (the gyroscopic moment stiffens the tilt), -1 backward; its
        // positive roots by bisection here. A thin disc: J_p = 2 J_d.
        let (a, l) = (0.14, 0.11);
        let ei = 205e9 * std::f64::consts::PI * 0.06f64.powi(4) / 64.0;
        let shaft = TiltCoupling::of(&overhung_shaft(a, l, ei)).unwrap();
        let (f11, f12, f22) = (l * l * (l + a) / (3.0 * ei), l * l / (2.0 * ei) + l * a / (3.0 * ei), l / ei + a / (3.0 * ei));
        let det = f11 * f22 - f12 * f12;
        let hand_k = [[f22 / det, -f12 / det], [-f12 / det, f11 / det]];
        let mut worst_k: f64 = 0.0;
        for i in 0..2 {
            for j in 0..2 {
                worst_k = worst_k.max((shaft.stiffness[i][j] / hand_k[i][j] - 1.0).abs());
            }
        }
        eprintln!("overhung disc: stiffness against the hand flexibility, worst {worst_k:e}");
        // measured: 1.2e-15 (round-off): bound 4e-15
        assert!(worst_k < 4e-15, "{:?} against {hand_k:?}", shaft.stiffness);
        let disc = FlywheelInertia { mass: 85.23, diametral: 1.32959, polar: 2.0 * 1.32959 };
        disc.validate().unwrap();
        let mass = shaft.condensed_mass(0.0, &disc);
        let rpm = std::f64::consts::PI / 30.0;
        let (mut worst, mut worst_sense): (f64, f64) = (0.0, 0.0);
        for spin in [0.0, 1800.0 * rpm, 6000.0 * rpm, 60_000.0 * rpm] {
            let whirls = shaft.whirl(&mass, 0.0, disc.polar, spin).unwrap();
            assert_eq!(whirls.len(), 4);
            let [k11, k12, k22] = [hand_k[0][0], hand_k[0][1], hand_k[1][1]];
            for sense in [1.0, -1.0] {
                let poly = |w: f64| (k11 - disc.mass * w * w) * (k22 - disc.diametral * w * w + sense * disc.polar * spin * w) - k12 * k12;
                let hand = positive_roots(&poly, 1e5);
                assert_eq!(hand.len(), 2, "{hand:?}");
                let model: Vec<f64> = if spin == 0.0 {
                    // no spin: the two senses share each frequency
                    whirls.iter().map(|w| w.frequency).step_by(2).collect()
                } else {
                    whirls.iter().filter(|w| w.is_forward() == (sense > 0.0)).map(|w| w.frequency).collect()
                };
                for (w, h) in model.iter().zip(&hand) {
                    worst = worst.max((w / h - 1.0).abs());
                    // measured: 2.7e-15 at most: bound 8e-15 (the bisection's own 1e-16)
                    assert!((w / h - 1.0).abs() < 8e-15, "spin {spin} rad/s, sense {sense}: {w} against {h} rad/s");
                }
            }
            if spin > 0.0 {
                // circular whirls: the sense is +-1
                for w in &whirls {
                    worst_sense = worst_sense.max((w.direction.abs() - 1.0).abs());
                }
                // measured: 1 - |direction| 0 (to the last bit): bound 1e-14
                assert!(worst_sense < 1e-14, "{whirls:?}");
                // the forward conical mode stiffens with the spin, the backward softens
                let conical = |forward: bool| whirls.iter().rfind(|w| w.is_forward() == forward).unwrap().frequency;
                let still = shaft.whirl(&mass, 0.0, disc.polar, 0.0).unwrap()[3].frequency;
                assert!(conical(true) > still && conical(false) < still, "{} {} {still}", conical(true), conical(false));
            }
        }
        eprintln!("overhung disc: whirl against the characteristic polynomial, worst {worst:e}; 1 - |direction| {worst_sense:e}");
    }

    /// The E6 inline-4's throws: segment, rod and piston at each pin, kg.
    const THROW_MASS: f64 = 14.96 + 2.01 + 0.45;
    /// The films of the interior journals: the secant of the bending run's bearing 3
    /// (2,042 N at 4.04 um), N/m.
    const FILM: f64 = 5e8;

    /// The full beam's frequencies (rad/s, ascending) with lumped masses at the pins
    /// (deflection), the flywheel's mass on its deflection and its diametral inertia on
    /// its slope, the outer journals held (`STIFF`) and `film` at the interior ones,
    /// without spin: `w^-2` the eigenvalues of `M^1/2 D M^1/2`, `D` the flexibility of
    /// the loaded degrees of freedom by the beam's own stiffness (no condensation).
    fn lumped_beam_frequencies(beam: &CrankBeam, throw_mass: f64, flywheel: &FlywheelInertia, film: f64) -> Vec<f64> {
        let n = 2 * beam.nodes();
        let mut k = beam.stiffness();
        let nb = beam.bearing_node.len();
        for (j, &i) in beam.bearing_node.iter().enumerate() {
            k[2 * i][2 * i] += if j == 0 || j == nb - 1 { STIFF } else { film };
        }
        let lu = LuK::factor(&k, n).unwrap();
        let f = beam.flywheel_node;
        let loaded: Vec<(usize, f64)> = beam.pin_node.iter().map(|&i| (2 * i, throw_mass)).chain([(2 * f, flywheel.mass), (2 * f + 1, flywheel.diametral)]).filter(|d| d.1 > 0.0).collect();
        let d = nalgebra::DMatrix::<f64>::from_fn(loaded.len(), loaded.len(), |a, b| {
            let mut unit = [0.0; NB];
            unit[loaded[b].0] = 1.0;
            (loaded[a].1 * loaded[b].1).sqrt() * lu.solve(&unit)[loaded[a].0]
        });
        let d = 0.5 * (&d + d.transpose());
        let mut w: Vec<f64> = d.symmetric_eigenvalues().iter().map(|mu| 1.0 / mu.sqrt()).collect();
        w.sort_by(f64::total_cmp);
        w
    }

    #[test]
    fn without_the_flywheels_rotary_inertia_the_tilt_coupling_is_the_bending_coordinates() {
        // Independent values: static condensation is transitive, so condensing the
        // flywheel's slope out of the tilt coupling's stiffness (the Schur complement
        // K_dd - K_ds K_ss^-1 K_sd) must give `BeamCoupling`'s, and its pin transfers
        // T_d + T_s (-K_ss^-1 K_sd); and with J_d = J_p = 0 the frequencies lie between
        // the full lumped beam's (below: the exact frequencies of the same masses) and
        // `BeamCoupling`'s (above: a Rayleigh-Ritz approximation on fewer static shapes).
        let beam = CrankBeam::of(&i4(), &BeamSections::e6()).unwrap();
        let tilt = TiltCoupling::of(&beam).unwrap();
        let bending = BeamCoupling::of(&beam).unwrap();
        let (n, s) = (bending.coordinates(), tilt.flywheel_slope());
        let kss = tilt.stiffness[s][s];
        let scale = bending.stiffness.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut worst: f64 = 0.0;
        for i in 0..n {
            for j in 0..n {
                let schur = tilt.stiffness[i][j] - tilt.stiffness[i][s] * tilt.stiffness[s][j] / kss;
                worst = worst.max((schur - bending.stiffness[i][j]).abs() / scale);
            }
            for c in 0..4 {
                let t = tilt.pin[c][i] - tilt.pin[c][s] * tilt.stiffness[s][i] / kss;
                worst = worst.max((t - bending.pin[c][i]).abs());
            }
        }
        eprintln!("slope condensed out of the tilt coupling against BeamCoupling: {worst:e}");
        // measured: 1.2e-13 (round-off of the Schur complement): bound 4e-13
        assert!(worst < 4e-13, "{worst:e}");
        let massless_disc = FlywheelInertia { mass: 85.23, diametral: 0.0, polar: 0.0 };
        let mass = tilt.condensed_mass(THROW_MASS, &massless_disc);
        for film in [0.0, FILM] {
            let first = tilt.whirl(&mass, film, 0.0, 188.5).unwrap()[0].frequency;
            let above = bending.first_frequency(&bending.condensed_mass(THROW_MASS, 85.23), film).unwrap();
            let below = lumped_beam_frequencies(&beam, THROW_MASS, &massless_disc, film)[0];
            let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
            eprintln!("J_d = J_p = 0, film {film:e}: lumped beam {} Hz <= tilt coupling {} Hz <= bending coordinates {} Hz", hz(below), hz(first), hz(above));
            // measured: above / first - 1 = 5.3e-7 without films and 1.3e-6 on them (the
            // slope's static shape barely moves the pins), first / below - 1 = 1.9e-4 and
            // 4.9e-5: bound 4e-6 on the first
            assert!(below <= first * (1.0 + 1e-12) && first <= above * (1.0 + 1e-12), "{below} {first} {above}");
            assert!(above / first - 1.0 < 4e-6, "{first} against {above}");
        }
    }

    #[test]
    fn the_spinning_e6_crank_whirls_undamped_and_splits_as_perturbation_theory_says() {
        // Independent values: (1) an undamped gyroscopic system (M, K symmetric positive
        // definite, G skew) is neutrally stable, its eigenvalues purely imaginary (e.g.
        // Meirovitch, Methods of Analytical Dynamics, sec. 6.12), which the general
        // (non-symmetric) Schur solver does not assume; (2) for small spin the split of a
        // mode that is double without spin is first order in it: with the complex
        // coordinate X + iY each sense obeys (K - w^2 M +- w Omega J_p e_s e_s^T) phi = 0,
        // so w_f - w_b = Omega J_p phi_s^2 + O(Omega^3), phi the mode without spin
        // normalised to phi^T M phi = 1 (here by a symmetric eigensolver of L^-1 K L^-T,
        // L L^T = M), phi_s its flywheel slope.
        let beam = CrankBeam::of(&i4(), &BeamSections::e6()).unwrap();
        let tilt = TiltCoupling::of(&beam).unwrap();
        let disc = FlywheelInertia::e6();
        let mass = tilt.condensed_mass(THROW_MASS, &disc);
        let n = tilt.coordinates();
        let mut k = nalgebra::DMatrix::<f64>::from_fn(n, n, |i, j| tilt.stiffness[i][j]);
        for i in 0..tilt.interior {
            k[(i, i)] += FILM;
        }
        let m = nalgebra::DMatrix::<f64>::from_fn(n, n, |i, j| mass[i][j]);
        let l = m.clone().cholesky().unwrap().l();
        let l_inv = l.clone().try_inverse().unwrap();
        let eig = (&l_inv * &k * l_inv.transpose()).symmetric_eigen();
        let mut modes: Vec<(f64, f64)> = (0..n).map(|i| {
            let phi = l_inv.transpose() * eig.eigenvectors.column(i);
            (eig.eigenvalues[i].sqrt(), phi[tilt.flywheel_slope()])
        }).collect();
        modes.sort_by(|a, b| a.0.total_cmp(&b.0));
        let rpm = std::f64::consts::PI / 30.0;
        let mut worst_growth: f64 = 0.0;
        let mut deviation = [[0.0f64; 2]; MAX_TILT];
        for spin_rpm in [0.0, 6.0, 60.0, 1800.0, 6000.0] {
            let whirls = tilt.whirl(&mass, FILM, disc.polar, spin_rpm * rpm).unwrap();
            assert_eq!(whirls.len(), 2 * n);
            for w in &whirls {
                worst_growth = worst_growth.max((w.growth / w.frequency).abs());
            }
            if spin_rpm == 0.0 {
                let mut worst_still: f64 = 0.0;
                for (pair, mode) in whirls.chunks(2).zip(&modes) {
                    worst_still = worst_still.max((pair[0].frequency / mode.0 - 1.0).abs()).max((pair[1].frequency / mode.0 - 1.0).abs());
                }
                eprintln!("no spin: whirl against the symmetric eigensolver, worst {worst_still:e}");
                // measured: 1.8e-14 (the double eigenvalues): bound 5.5e-14
                assert!(worst_still < 5.5e-14, "{whirls:?} against {modes:?}");
                continue;
            }
            let forward: Vec<f64> = whirls.iter().filter(|w| w.is_forward()).map(|w| w.frequency).collect();
            let backward: Vec<f64> = whirls.iter().filter(|w| !w.is_forward()).map(|w| w.frequency).collect();
            assert_eq!((forward.len(), backward.len()), (n, n), "{whirls:?}");
            for (i, mode) in modes.iter().enumerate() {
                let split = forward[i] - backward[i];
                let first_order = spin_rpm * rpm * disc.polar * mode.1 * mode.1;
                eprintln!("{spin_rpm} rpm, mode {}: {:.3} Hz, forward - backward {:.6} Hz, first order {:.6} Hz", i + 1, mode.0 / (2.0 * std::f64::consts::PI), split / (2.0 * std::f64::consts::PI), first_order / (2.0 * std::f64::consts::PI));
                if spin_rpm == 6.0 || spin_rpm == 60.0 {
                    deviation[i][(spin_rpm == 60.0) as usize] = (split / first_order - 1.0).abs();
                }
                assert!(split > 0.0, "mode {}: the forward whirl must lie above the backward", i + 1);
            }
        }
        for (i, d) in deviation.iter().enumerate().take(n) {
            eprintln!("mode {}: split / first order - 1 = {:e} at 6 rpm, {:e} at 60 rpm", i + 1, d[0], d[1]);
        }
        eprintln!("largest |Re lambda| / Im lambda: {worst_growth:e}");
        // measured: 7.0e-15: bound 2.1e-14
        assert!(worst_growth < 2.1e-14, "{worst_growth:e}");
        for (i, d) in deviation.iter().enumerate().take(n) {
            // measured: 8.2e-6 at most at 60 rpm: bound 2.5e-5
            assert!(d[1] < 2.5e-5, "mode {}: {d:?}", i + 1);
        }
        // the flywheel's two modes (the splits above 0.5 Hz at 60 rpm): the rest is second
        // order in the spin, 100 times smaller at a tenth of it (measured 100.0 and 99.98)
        for d in &deviation[..2] {
            assert!((d[1] / d[0] - 100.0).abs() < 1.0, "{d:?}");
        }
    }

    #[test]
    fn the_e6_flywheels_tilt_lowers_its_mode_on_the_films() {
        // Independent value: the full beam's lumped masses (pins, the flywheel's mass and
        // its diametral inertia on its slope), no condensation, without spin
        // (`lumped_beam_frequencies`); the tilt coupling is Guyan's reduction of it, so
        // its frequencies lie a little above.
        let e = i4();
        let beam = CrankBeam::of(&e, &BeamSections::e6()).unwrap();
        let tilt = TiltCoupling::of(&beam).unwrap();
        let bending = BeamCoupling::of(&beam).unwrap();
        let disc = FlywheelInertia::e6();
        disc.validate().unwrap();
        let mass = tilt.condensed_mass(THROW_MASS, &disc);
        let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
        let rpm = std::f64::consts::PI / 30.0;
        for film in [0.0, FILM] {
            let lumped = lumped_beam_frequencies(&beam, THROW_MASS, &disc, film);
            let still = tilt.whirl(&mass, film, disc.polar, 0.0).unwrap();
            let without_tilt = bending.first_frequency(&bending.condensed_mass(THROW_MASS, disc.mass), film).unwrap();
            eprintln!("film {film:e}: without tilt {:.2} Hz; with tilt {:?} Hz; lumped beam {:?} Hz", hz(without_tilt), still.iter().step_by(2).map(|w| hz(w.frequency)).collect::<Vec<_>>(), lumped.iter().map(|w| hz(*w)).collect::<Vec<_>>());
            for (i, (w, exact)) in still.iter().step_by(2).zip(&lumped).take(2).enumerate() {
                eprintln!("  mode {}: tilt coupling / lumped beam - 1 = {:e}", i + 1, w.frequency / exact - 1.0);
                // measured: mode 1 3.0e-5 without films, 7.4e-6 on them; mode 2 2.4e-3
                // and 7.2e-4
                let bound = [9e-5, 7e-3][i];
                assert!(w.frequency >= exact * (1.0 - 1e-12) && w.frequency / exact - 1.0 < bound, "{} Hz against {} Hz", hz(w.frequency), hz(*exact));
            }
        }
        // the dynamic amplification 1 / |1 - (f / f_n)^2| of the lowest modes at the
        // flat-plane inline-4's firing orders 2, 4, 6 at 1800 rpm
        let at_1800 = tilt.whirl(&mass, FILM, disc.polar, 1800.0 * rpm).unwrap();
        let no_tilt = hz(bending.first_frequency(&bending.condensed_mass(THROW_MASS, disc.mass), FILM).unwrap());
        let first = |forward: bool| hz(at_1800.iter().find(|w| w.is_forward() == forward).unwrap().frequency);
        let second = |forward: bool| hz(at_1800.iter().filter(|w| w.is_forward() == forward).nth(1).unwrap().frequency);
        let amplification = |f: f64, fn_: f64| 1.0 / (1.0 - (f / fn_).powi(2)).abs();
        for (name, fn_) in [("without tilt", no_tilt), ("first forward", first(true)), ("first backward", first(false)), ("second forward", second(true)), ("second backward", second(false))] {
            println!("1800 rpm, {name} {fn_:.2} Hz: amplification at 60 / 120 / 180 Hz {:.3} / {:.3} / {:.3}", amplification(60.0, fn_), amplification(120.0, fn_), amplification(180.0, fn_));
        }
        println!("Campbell diagram of the E6 bending crank on {FILM:e} N/m films (Hz, forward / backward):");
        for spin_rpm in (0..=6000).step_by(600) {
            let whirls = tilt.whirl(&mass, FILM, disc.polar, spin_rpm as f64 * rpm).unwrap();
            let f: Vec<String> = whirls.iter().filter(|w| w.is_forward() || spin_rpm == 0).map(|w| format!("{:.2}", hz(w.frequency))).collect();
            let b: Vec<String> = whirls.iter().filter(|w| !w.is_forward() || spin_rpm == 0).map(|w| format!("{:.2}", hz(w.frequency))).collect();
            println!("{spin_rpm:5} rpm: forward {f:?}, backward {b:?}");
        }
    }

    #[test]
    fn a_force_on_the_spinning_disc_whirls_as_its_forward_and_backward_parts_say() {
        // Independent value: with the complex coordinate r = x + i y the two senses
        // separate, M r'' - i Omega P r' + K r = i F cos(w t) e (P = J_p on the slope, e
        // the loaded coordinate): r = i a e^{i w t} + i b e^{-i w t} with the real 2 x 2
        // solves (K - w^2 M + w Omega P) a = F e / 2 (forward) and (K - w^2 M - w Omega P) b
        // = F e / 2 (backward), by Cramer's rule here, so that x = (b - a) sin(w t), y = (a +
        // b) cos(w t): the amplitudes Q_x = i (a - b), Q_y = a + b. The overhung disc of the
        // whirl test (hand flexibility), a force on the disc and then a moment.
        let (a_span, l) = (0.14, 0.11);
        let ei = 205e9 * std::f64::consts::PI * 0.06f64.powi(4) / 64.0;
        let shaft = TiltCoupling::of(&overhung_shaft(a_span, l, ei)).unwrap();
        let disc = FlywheelInertia::e6();
        let mass = shaft.condensed_mass(0.0, &disc);
        let k = shaft.stiffness;
        let (spin, w) = (1800.0 * std::f64::consts::PI / 30.0, 2.0 * std::f64::consts::PI * 120.0);
        let mut worst: f64 = 0.0;
        for loaded in [0, 1] {
            let mut force = [0.0; MAX_TILT];
            force[loaded] = 1000.0;
            let q = shaft.forced_response(&mass, 0.0, disc.polar, spin, w, &force).unwrap();
            let solve = |sense: f64| {
                let (m11, m12, m22) = (k[0][0] - w * w * disc.mass, k[0][1], k[1][1] - w * w * disc.diametral + sense * w * spin * disc.polar);
                let det = m11 * m22 - m12 * m12;
                let (f0, f1) = (force[0] / 2.0, force[1] / 2.0);
                [(f0 * m22 - m12 * f1) / det, (m11 * f1 - m12 * f0) / det]
            };
            let (a, b) = (solve(1.0), solve(-1.0));
            for c in 0..2 {
                let (hand_x, hand_y) = (a[c] - b[c], a[c] + b[c]);
                let size = hand_x.abs().max(hand_y.abs());
                for err in [q[c][0].re, q[c][0].im - hand_x, q[c][1].re - hand_y, q[c][1].im] {
                    worst = worst.max(err.abs() / size);
                }
            }
        }
        eprintln!("forced overhung disc against its forward and backward parts: {worst:e}");
        // measured: 2.1e-15 (round-off): bound 6e-15
        assert!(worst < 6e-15, "{worst:e}");
    }

    #[test]
    fn the_flywheels_tilt_moves_the_films_dynamic_loads_at_the_firing_orders() {
        // Independent value: at a vanishing frequency the response is the statics of the
        // condensed beam, K Q = F, by the crate's LU; then the estimate of
        // how much the tilt changes the interior films' loads under the flat-plane
        // inline-4's even orders (equal forces at the four pins, in phase), per newton at
        // each pin: k_s |Q_y| at bearings 2-4 and the flywheel's swing, with the flywheel's
        // rotary inertia (J_d, J_p of Table 5.2) and without it (J_d = J_p = 0, the bending
        // coordinates as coupled today to 1.3e-6, above).
        let beam = CrankBeam::of(&i4(), &BeamSections::e6()).unwrap();
        let tilt = TiltCoupling::of(&beam).unwrap();
        let n = tilt.coordinates();
        let mut force = [0.0; MAX_TILT];
        for row in tilt.pin.iter().take(4) {
            for k in 0..n {
                force[k] += row[k];
            }
        }
        let with = FlywheelInertia::e6();
        let without = FlywheelInertia { diametral: 0.0, polar: 0.0, ..with };
        let spin = 1800.0 * std::f64::consts::PI / 30.0;
        let mut k = tilt.stiffness;
        for (i, row) in k.iter_mut().enumerate().take(tilt.interior) {
            row[i] += FILM;
        }
        let statics = LuK::factor(&k, n).unwrap().solve(&force);
        let slow = tilt.forced_response(&tilt.condensed_mass(THROW_MASS, &with), FILM, with.polar, spin, 1e-9, &force).unwrap();
        let errors: Vec<f64> = (0..n).map(|i| ((slow[i][1].re - statics[i]) / statics[i]).abs().max(slow[i][1].im.abs().max(slow[i][0].norm()) / statics[i].abs())).collect();
        let worst = errors.iter().fold(0.0f64, |m, e| m.max(*e));
        eprintln!("forced response at 1e-9 rad/s against the statics, per coordinate: {errors:?}");
        // measured: 5.9e-13 at the flywheel's slope, 4e-15 at the front journal: the
        // gyroscopic coupling w J_p Omega against the stiffness, first order in w (at
        // 1e-3 rad/s 5.9e-7): bound 1.8e-12
        assert!(worst < 1.8e-12, "{worst:e}");
        for order in [2.0, 4.0, 6.0] {
            let f = order * 30.0;
            let w = 2.0 * std::f64::consts::PI * f;
            let mut line = format!("order {order} ({f} Hz):");
            for (name, disc) in [("without tilt", &without), ("with tilt", &with)] {
                let q = tilt.forced_response(&tilt.condensed_mass(THROW_MASS, disc), FILM, disc.polar, spin, w, &force).unwrap();
                let films: Vec<String> = (0..tilt.interior).map(|j| format!("{:.3}", FILM * q[j][1].norm())).collect();
                line += &format!(" {name}: films {films:?} N/N (static {:?}), flywheel |Y| {:.3e} |X| {:.3e} m/N (static {:.3e});", (0..tilt.interior).map(|j| format!("{:.3}", FILM * statics[j])).collect::<Vec<_>>(), q[tilt.flywheel()][1].norm(), q[tilt.flywheel()][0].norm(), statics[tilt.flywheel()]);
            }
            println!("{line}");
        }
    }

    #[test]
    fn an_inadmissible_flywheel_or_whirl_input_is_refused() {
        for (name, disc) in [
            ("flywheel_mass", FlywheelInertia { mass: 0.0, ..FlywheelInertia::e6() }),
            ("flywheel_diametral_inertia", FlywheelInertia { diametral: f64::NAN, ..FlywheelInertia::e6() }),
            ("flywheel_polar_inertia", FlywheelInertia { polar: -1.0, ..FlywheelInertia::e6() }),
            ("flywheel_polar_inertia", FlywheelInertia { polar: 2.7, ..FlywheelInertia::e6() }),
        ] {
            assert_eq!(disc.validate().unwrap_err().parameter, name);
        }
        let tilt = TiltCoupling::of(&overhung_shaft(0.14, 0.11, 1.3e5)).unwrap();
        let disc = FlywheelInertia { diametral: 0.0, polar: 0.0, ..FlywheelInertia::e6() };
        // a flywheel without diametral inertia on a shaft without throws: a massless slope
        assert!(tilt.whirl(&tilt.condensed_mass(0.0, &disc), 0.0, 0.0, 0.0).unwrap_err().contains("singular"));
        let mass = tilt.condensed_mass(0.0, &FlywheelInertia::e6());
        assert!(tilt.whirl(&mass, 0.0, 2.45, f64::NAN).unwrap_err().contains("spin"));
        assert!(tilt.whirl(&mass, -1.0, 2.45, 100.0).unwrap_err().contains("support"));
        let mut force = [0.0; MAX_TILT];
        force[0] = 1.0;
        assert!(tilt.forced_response(&mass, 0.0, 2.45, 100.0, f64::NAN, &force).unwrap_err().contains("finite"));
        // forced at a natural frequency (without spin: the stiffness minus w^2 M singular)
        let w = tilt.whirl(&mass, 0.0, 2.45, 0.0).unwrap()[0].frequency;
        let resonant = tilt.forced_response(&mass, 0.0, 2.45, 0.0, w, &force);
        assert!(resonant.as_ref().map_or(true, |q| q[0][1].norm() > 1e3 * tilt.forced_response(&mass, 0.0, 2.45, 0.0, 0.0, &force).unwrap()[0][1].norm()), "{resonant:?}");
    }

    #[test]
    fn inadmissible_sections_are_refused_by_name() {
        let e = i4();
        for (name, edit) in [
            ("web_width", Box::new(|s: &mut BeamSections| s.web_width = 0.04) as Box<dyn Fn(&mut BeamSections)>),
            ("web_depth", Box::new(|s: &mut BeamSections| s.web_depth = 0.03)),
            ("youngs_modulus", Box::new(|s: &mut BeamSections| s.youngs_modulus = f64::NAN)),
            ("pin_length", Box::new(|s: &mut BeamSections| s.pin_length = -1.0)),
        ] {
            let mut s = BeamSections::e6();
            edit(&mut s);
            assert_eq!(CrankBeam::of(&e, &s).unwrap_err().parameter, name);
        }
        // pin and webs longer than the span between the bearings
        let mut s = BeamSections::e6();
        s.pin_length = 0.10;
        assert_eq!(CrankBeam::of(&e, &s).unwrap_err().parameter, "mb1_z");
        let beam = CrankBeam::of(&e, &BeamSections::e6()).unwrap();
        assert!(beam.deflection(&[0.0, 0.0, 0.0, 0.0, 1e8], &[(0, 1.0)]).is_err());
        assert!(beam.deflection(&[1e8; 4], &[(0, 1.0)]).is_err());
        assert!(beam.first_mode_on_rigid_supports(STIFF, 0.0).is_err());
    }
}
