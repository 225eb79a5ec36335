//! The N-cylinder inline crank train (N = 1..[`MAX_CYLINDERS`]): one rigid
//! crank body (N throws and the flywheel) floating in N + 1 main bearings, and
//! per cylinder a connecting rod and a piston with its secondary motion, each
//! cylinder exactly the single-cylinder model of [`super::model`] with the ideal or
//! the floating big end (docs/model.md sections 4.7, 4.8).
//!
//! Coordinates `q` ([`NI`] = 5 + 2 [`MAX_CYLINDERS`] + 2 [`MAX_BENDING`] + 2 + 2
//! [`MAX_CYLINDERS`], those of absent cylinders and bearings locked at 0): `theta` ([`TH`]), the crank-body pose
//! `X0, Y0, alpha, beta` ([`X0`] .. [`AY`], as in [`super::model`]: `R = Ry(beta)
//! Rx(alpha) Rz(theta)`, `O = (X0, Y0, 0)` in the plane of throw 1), per cylinder `c`
//! (0-based) the lateral pin displacement [`xp`]`(c)` and the piston tilt [`gp`]`(c)`,
//! and with the crankshaft's bending ([`Inline::bending`]; locked without it) the
//! deflections of each interior journal and of the flywheel from the line through the
//! outer journals, global X and Y ([`bend`]`(k, axis)`; docs/model.md section 4.10), the
//! flywheel's slope relative to the rigid body's axis, `dx/dz` and `dy/dz` ([`slope`]`(axis)`;
//! with the flywheel's tilt, the default with bending), and with floating big ends (`base.ideal_big_end = false`; locked otherwise) each cylinder's
//! crank-pin centre relative to its rod's big-end eye centre, global X and Y
//! ([`be`]`(c, axis)`: the single-cylinder model's `e = B - E`, section 4.7).
//!
//! Geometry: throw `c` at `z_c = c * spacing`, its crank pin the body point
//! `(r sin phi_c, r cos phi_c, z_c)` (cylinder `c` is at its TDC when `theta = phi_c`);
//! main bearing `j` at `z = mb1_z + j * spacing`; the flywheel at
//! `(N - 1) spacing + flywheel_z`. Every throw carries one crankshaft segment
//! with the single-cylinder crankshaft's mass, centre of mass and inertia
//! turned with its throw ([`CrankBody`]). Cylinder `c` fires at
//! `theta = fire_c = k 4 pi / N`, `k` its place in the firing order; its cycle
//! angle `theta - fire_c` is the `theta_<c>` output its combustion unit takes,
//! and its throw must point there (`phi_c = fire_c mod 2 pi`, checked).
//!
//! Forces as in [`super::model`] (signs of docs/model.md section 1), per
//! cylinder and per bearing; the block's shaking force and moment are the
//! inertia forces `-sum m a` and their moments (the gas forces on pistons and
//! heads cancel inside the block; weight excluded).
//!
//! Bending (docs/model.md section 4.10): the beam of [`super::crank_beam`] condensed
//! onto the interior journals, the flywheel's deflection and its slope
//! ([`CrankCoupling::Tilt`], or without the slope [`CrankCoupling::Deflection`]). An
//! interior journal and the flywheel sit at the rigid body's point plus their deflection;
//! each crank pin and each crankshaft segment's mass are moved by the load transfer `T`
//! times the coordinates (global X, Y: the beam is isotropic, so the deflections need not
//! turn with the shaft); the elastic force `-K_r d` acts on them and its energy is in
//! `potential_energy`. With the tilt the flywheel is a body of its own for its rotation:
//! its orientation is the rigid body's `R` turned by the small rotation of its slopes,
//! `S R` with `S = Ry(dx/dz) Rx(-dy/dz)`, and its kinetic energy is written with that
//! body's angular velocity, so that its diametral inertia on the slopes, the gyroscopic
//! moment `J_p Omega` of its spin and the convective terms all come from the one kinetic
//! energy, as for every other body; its rotary inertia is then left out of the rigid
//! body's ([`CrankBody::flywheel_rotor`]), so that it is counted once. Without bending the extra coordinates are locked and the engine is
//! integrated over its first [`rigid_coordinates`] of 2, 4 or 6 cylinders alone, the least
//! of these that holds its cylinders (9, 13 or [`NI_RIGID`] = 17; with bending and ideal big
//! ends over the first [`NI_BENT`]), so the rigid engine's arithmetic is unchanged.
//!
//! Cost (what the profile of the shipped inline-4 showed, docs/model.md section 4.8): the
//! jets carry one gradient entry per integrated coordinate, so the count is chosen by
//! cylinders; the outer products of the equations of motion run over the entries where a
//! body's gradients are nonzero ([`Support`], scanned once per body); the step start's
//! evaluation (the unit's output evaluation) also gives the kinematics the step's
//! linearisation is taken about ([`InlineTrain::set_linearisation_from`]); the kinematics
//! and the mass matrix's LU factors at the state a step ended at are kept ([`StateCache`])
//! for the output evaluation that follows there with the master's new inputs, and used only
//! when the state is that one to the bit. Each of these leaves every bit as it was. Never: a speed-up that reorders a sum, or a cache that
//! outlives the state it was computed at.
//!
//! Floating big ends (docs/model.md section 4.8): each rod closes its loop from its eye
//! centre `E = B - e` and carries its cylinder's big-end bearing inputs, the film force
//! (rod frame) through the rod-frame eccentricity and the torque through the pin's
//! rotation relative to the rod, `w3 - phi'`, by the single-cylinder model's helpers
//! ([`super::model::rigid_rod`], [`super::model::big_end_eye`],
//! [`super::model::in_rod_frame`]); their power is the work group [`W_BE`].
//!
//! Coupled torsion (docs/model.md section 4.9; `torsion.coupling = Coupled`, locked
//! otherwise): each throw's twist against the flywheel [`tw`]`(c)` and the damper ring's angle
//! [`TW_RING`], after every other coordinate (so that every engine with the superposed torsion
//! is integrated over exactly the coordinates it had before; [`NI_BE`]); `theta` is then the
//! flywheel's angle. Throw `c`'s pin is `R Rz(phi_c) rho` and its crankshaft segment a body of
//! its own turning with `theta + phi_c` ([`CoupledTwist`], [`Segment`]); the rigid body keeps
//! the flywheel and the journals. The chain's springs are in `potential_energy`, its damping's
//! power is the work group [`W_TORSION`], each main bearing's friction torque acts on the
//! throws beside it ([`bearing_torque_shares`]).
//!
//! Architecture invariant: plain functions and data, SI units, no FMI types;
//! the single-cylinder model [`super::model`] is not touched by anything here.

use super::crank_beam::{BeamSections, BendingData, CrankBeam, CrankCoupling, MAX_BENDING, MAX_TILT};
use super::integrator::{EvalK, MechSystem, StepError, Tolerances, TrBdf2, advance_quadratures};
use super::jet::{JetK, RateK};
use super::linalg::{LuK, MatK, VecK};
use super::model::{big_end_eye, in_rod_frame, rigid_rod, rotation, Linear2, Params};
use super::torsion::{Torsion, TorsionCoupling, TorsionData, TorsionState};
use e6_data::admissibility::Inadmissible;
use serde::{Deserialize, Serialize};

/// Most cylinders of one inline crank train.
pub const MAX_CYLINDERS: usize = 6;
/// Most main bearings (one more than the cylinders).
pub const MAX_BEARINGS: usize = MAX_CYLINDERS + 1;
/// Number of coordinates.
pub const NI: usize = NI_BE + MAX_CYLINDERS + 1;
/// Number of coordinates with floating big ends and the superposed torsion: the first of
/// the [`NI`] (the coupled twist's coordinates come last, so that every engine with the
/// superposed torsion is integrated over exactly the coordinates it had before they existed).
pub const NI_BE: usize = NI_BENT + 2 * MAX_CYLINDERS;
/// Number of coordinates with the crankshaft's bending and ideal big ends: the first of the
/// [`NI`] (the floating big ends' coordinates come last, so that the bending engine with
/// ideal big ends is integrated over these alone, as before they existed).
pub const NI_BENT: usize = NI_RIGID + 2 * MAX_BENDING + 2;
/// Number of coordinates without the crankshaft's bending: the first of the [`NI`]. The
/// rigid engine is integrated with these alone (the jets, the LU and TR-BDF2 are generic
/// over the count), so that its arithmetic, and its cost, are what they were before the
/// bending coordinates existed.
pub const NI_RIGID: usize = rigid_coordinates(MAX_CYLINDERS);

/// Number of coordinates of the rigid engine of `cylinders` cylinders (no bending, ideal
/// big ends, the superposed torsion): the crank body's five and each cylinder's [`xp`],
/// [`gp`], which are the first `5 + 2 cylinders` of the [`NI`] (cylinder `c`'s are `5 + 2c`
/// and `6 + 2c`), so that the coordinates of the absent cylinders come after them. The
/// rigid engine is integrated over [`rigid_coordinates`]`(2)` = 9, `(4)` = 13 or
/// [`NI_RIGID`] = 17 coordinates, the least of these that holds its cylinders
/// ([`InlineTrain`]'s one choice of the count): the dropped coordinates are locked, every
/// gradient entry of theirs an exact zero that no sum adds, so the arithmetic is the same
/// and the jets and the outer products are shorter (docs/model.md section 4.8).
pub const fn rigid_coordinates(cylinders: usize) -> usize {
    5 + 2 * cylinders
}

/// A state vector of the inline crank train.
pub type VecI = VecK<NI>;

/// The first `K` coordinates of a state.
fn head<const K: usize>(x: &VecI) -> VecK<K> {
    let mut h = [0.0; K];
    h.copy_from_slice(&x[..K]);
    h
}

/// A state of the first `K` coordinates, the others (locked) 0.
fn widen<const K: usize>(x: &VecK<K>) -> VecI {
    let mut w = [0.0; NI];
    w[..K].copy_from_slice(x);
    w
}

pub const TH: usize = 0;
pub const X0: usize = 1;
pub const Y0: usize = 2;
pub const AX: usize = 3;
pub const AY: usize = 4;
/// Lateral pin displacement of cylinder `c` (0-based).
pub const fn xp(c: usize) -> usize {
    5 + 2 * c
}
/// Piston tilt of cylinder `c` (0-based).
pub const fn gp(c: usize) -> usize {
    6 + 2 * c
}
/// Deflection along global X (`axis` 0) or Y (1) of bending coordinate `k` from the line
/// through the outer journals: interior journal `k` (0-based: main bearing `k + 2` from the
/// front) for `k < cylinders - 1`, the flywheel for `k = cylinders - 1`.
pub const fn bend(k: usize, axis: usize) -> usize {
    5 + 2 * MAX_CYLINDERS + 2 * k + axis
}
/// The flywheel's slope on its overhang relative to the rigid body's axis (the line through
/// the outer journals): `dx/dz` (`axis` 0: a turn about +Y) or `dy/dz` (1: a turn about
/// -X), the derivative of the X or Y deflection along the crank axis, rad (with the
/// flywheel's tilt; locked without).
pub const fn slope(axis: usize) -> usize {
    5 + 2 * MAX_CYLINDERS + 2 * MAX_BENDING + axis
}
/// The state index of coordinate `k` of one plane of the coupling `b` along `axis`: the
/// deflections' [`bend`], the flywheel's slope's [`slope`].
fn coordinate_index(b: &CrankCoupling, k: usize, axis: usize) -> usize {
    if b.flywheel_slope() == Some(k) { slope(axis) } else { bend(k, axis) }
}
/// Floating big end of cylinder `c` (0-based): the crank-pin centre relative to the rod's
/// big-end eye centre along global X (`axis` 0) or Y (1), the single-cylinder model's
/// `BX`, `BY` (docs/model.md section 4.7).
pub const fn be(c: usize, axis: usize) -> usize {
    NI_BENT + 2 * c + axis
}

/// Coupled torsion (`torsion.coupling = Coupled`; locked otherwise): the twist of throw `c`
/// (0-based) against the flywheel, whose angle is `theta` (docs/model.md section 4.9).
pub const fn tw(c: usize) -> usize {
    NI_BE + c
}
/// Coupled torsion with a damper: the damper ring's angle against the flywheel.
pub const TW_RING: usize = NI_BE + MAX_CYLINDERS;

/// Work groups of the energy balance.
pub const NW: usize = 8;
pub const W_GAS: usize = 0;
pub const W_LOAD: usize = 1;
/// Work of all main bearings' inputs (forces, torques and their linearisation).
pub const W_MB: usize = 2;
pub const W_SKIRT: usize = 3;
pub const W_RING: usize = 4;
/// Work of the speed control (`prescribed_speed`).
pub const W_DRIVE: usize = 5;
/// Work of all floating big ends' bearing inputs (film forces, torques and their
/// linearisation; 0 with ideal big ends).
pub const W_BE: usize = 6;
/// Work of the coupled torsion's damping (the shaft's stiffness-proportional damping and
/// the damper's dashpot; 0 with the superposed torsion, whose twist is outside the balance).
pub const W_TORSION: usize = 7;
/// FMI names of the work outputs, in index order.
pub const WORK_NAMES: [&str; NW] = ["work_gas", "work_load", "work_mb", "work_skirt", "work_ring", "work_drive", "work_be", "work_torsion"];

/// The engine: cylinder count, throws, firing order and the single-cylinder data.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Inline {
    pub cylinders: usize,
    /// Throw angle `phi_c` of each cylinder, rad (entries beyond `cylinders` unused).
    pub throw_angles: [f64; MAX_CYLINDERS],
    /// Cylinder numbers (1-based) in firing order.
    pub firing_order: Vec<usize>,
    /// Distance between neighbouring throws (and bearings), m.
    pub spacing: f64,
    /// Per-cylinder data (piston, rod, crank radius, one crankshaft segment), the
    /// flywheel (`flywheel_z` beyond the last throw), `mb1_z` (front bearing from throw
    /// 1), load, gravity and the idealisations, `ideal_big_end` for every cylinder.
    /// `mb2_z`, `journal_initial` and `flexible` are not used (no rod or crank modes).
    pub base: Params,
    /// Throw sections, material and damping of the crankshaft's torsion, and the damper.
    pub torsion: TorsionData,
    /// The crankshaft's bending across the throws coupled into the dynamics (the beam of
    /// the [`torsion`](Self::torsion) throw in this material); `None`: the rigid crank body.
    pub bending: Option<BendingData>,
}

impl Inline {
    /// The E6 as an N-cylinder inline engine: E6 cylinders, throws and firing order as given,
    /// throw pitch the E6 bearing span (`e6_data::inline`).
    pub fn e6(cylinders: usize, throw_angles_deg: &[f64], firing_order: &[usize]) -> Inline {
        let mut throw_angles = [0.0; MAX_CYLINDERS];
        for (t, a) in throw_angles.iter_mut().zip(throw_angles_deg) {
            *t = a.to_radians();
        }
        Inline { cylinders, throw_angles, firing_order: firing_order.to_vec(), spacing: e6_data::inline::THROW_PITCH, base: Params::e6(), torsion: TorsionData::e6(), bending: None }
    }

    /// The crankshaft as a beam (docs/model.md section 4.10), in the material of `bending`.
    pub fn beam(&self, bending: &BendingData) -> Result<CrankBeam, Inadmissible> {
        CrankBeam::of(self, &BeamSections::of(&self.torsion, bending))
    }

    /// Centre of mass of throw `c`'s crankshaft segment in the crank-body frame: the
    /// single-cylinder crankshaft's, turned to the throw and moved to `z_c`.
    pub fn segment_com(&self, c: usize) -> [f64; 3] {
        let p = &self.base;
        let (x, y) = turn(self.throw_angles[c], p.crankshaft_com[0], p.crankshaft_com[1]);
        [x, y, p.crankshaft_com[2] + self.throw_z(c)]
    }

    /// Polar inertia of one throw's crankshaft segment about the crank axis.
    pub fn segment_polar_inertia(&self) -> f64 {
        let p = &self.base;
        p.crankshaft_inertia[2] + p.crankshaft_mass * (p.crankshaft_com[0].powi(2) + p.crankshaft_com[1].powi(2))
    }

    /// Torsional inertia lumped at one throw: the crankshaft segment, the rod's rotating
    /// part `m_rod (1 - a / L) r^2` and the mean of the reciprocating part
    /// `(m_piston + m_rod a / L) r^2 / 2` (the two-mass rod of Den Hartog, ch. 5).
    pub fn throw_inertia(&self) -> f64 {
        let p = &self.base;
        let k = p.conrod_com_from_big_end / p.conrod_length;
        let r2 = p.crank_radius * p.crank_radius;
        self.segment_polar_inertia() + p.conrod_mass * (1.0 - k) * r2 + 0.5 * (p.piston_mass + p.conrod_mass * k) * r2
    }

    /// Journal length between the webs of neighbouring throws (the throw pitch less the
    /// pin and two webs).
    pub fn journal_length(&self) -> f64 {
        self.spacing - self.torsion.pin_length - 2.0 * self.torsion.web_thickness
    }

    /// Plain journal-diameter shaft from the rear main bearing to the flywheel.
    pub fn flywheel_shaft_length(&self) -> f64 {
        self.base.flywheel_z - (self.base.mb1_z + self.spacing)
    }

    /// The torsional chain: `cylinders` throw inertias, the flywheel (and the damper
    /// ring), throw-to-throw springs `G J / L_e` by Carter's formula, the last throw to
    /// the flywheel `G J / (L_e / 2 + flywheel shaft)` (docs/model.md section 4.9).
    pub fn torsion_model(&self) -> Result<Torsion, String> {
        let t = &self.torsion;
        let gj = t.shear_modulus * std::f64::consts::PI * t.journal_diameter.powi(4) / 32.0;
        let le = super::torsion::carter_length(t, self.journal_length(), self.base.crank_radius);
        let mut inertia = vec![self.throw_inertia(); self.cylinders];
        inertia.push(self.base.flywheel_inertia[2]);
        let mut springs = vec![gj / le; self.cylinders - 1];
        springs.push(gj / (0.5 * le + self.flywheel_shaft_length()));
        Torsion::chain(&inertia, &springs, t.damping_ratio, t.damper.as_ref())
    }

    pub fn bearings(&self) -> usize {
        self.cylinders + 1
    }
    /// Axial position of throw `c`.
    pub fn throw_z(&self, c: usize) -> f64 {
        c as f64 * self.spacing
    }
    /// Axial position of main bearing `j` (0-based from the front).
    pub fn bearing_z(&self, j: usize) -> f64 {
        self.base.mb1_z + j as f64 * self.spacing
    }
    pub fn flywheel_z(&self) -> f64 {
        self.throw_z(self.cylinders - 1) + self.base.flywheel_z
    }
    /// Crank angle of cylinder `c`'s firing TDC, in `[0, 4 pi)`.
    pub fn firing_angle(&self, c: usize) -> f64 {
        let k = self.firing_order.iter().position(|&x| x == c + 1).unwrap_or(0);
        k as f64 * 4.0 * std::f64::consts::PI / self.cylinders as f64
    }

    /// Check the engine layout and the per-cylinder data; errors name the FMI parameter.
    pub fn validate(&self) -> Result<(), Inadmissible> {
        let n = self.cylinders;
        if !(1..=MAX_CYLINDERS).contains(&n) {
            return Err(Inadmissible::new("cylinders", n as f64, format!("must be 1 to {MAX_CYLINDERS}")));
        }
        let mut seen = self.firing_order.clone();
        seen.sort_unstable();
        if seen != (1..=n).collect::<Vec<_>>() {
            let order = self.firing_order.iter().map(|c| c.to_string()).collect::<Vec<_>>().join("-");
            return Err(Inadmissible::new("firing_order", f64::NAN, format!("`{order}` must name each of the cylinders 1 to {n} once")));
        }
        if !(self.spacing > 0.0 && self.spacing.is_finite()) {
            return Err(Inadmissible::new("cylinder_spacing", self.spacing, "must be positive"));
        }
        let two_pi = 2.0 * std::f64::consts::PI;
        for c in 0..n {
            let phi = self.throw_angles[c];
            let name = format!("throw_angle_{}", c + 1);
            if !phi.is_finite() {
                return Err(Inadmissible::new(&name, phi, "must be finite"));
            }
            // the throw must point where the firing order puts the cylinder's TDC
            let d = (phi - self.firing_angle(c)).rem_euclid(two_pi);
            if d.min(two_pi - d) > 1e-9 {
                return Err(Inadmissible::new(
                    &name,
                    phi,
                    format!("does not fit the firing order: cylinder {} fires at {:.1} deg, so its throw must be at {:.1} deg (mod 360)", c + 1, self.firing_angle(c).to_degrees(), self.firing_angle(c).to_degrees().rem_euclid(360.0)),
                ));
            }
        }
        let t = &self.torsion;
        for (name, x) in [("shear_modulus", t.shear_modulus), ("journal_diameter", t.journal_diameter), ("pin_diameter", t.pin_diameter), ("pin_length", t.pin_length), ("web_thickness", t.web_thickness), ("web_width", t.web_width)] {
            if !(x > 0.0 && x.is_finite()) {
                return Err(Inadmissible::new(name, x, "must be positive"));
            }
        }
        if !(self.journal_length() > 0.0) {
            return Err(Inadmissible::new("cylinder_spacing", self.spacing, format!("leaves no journal between the throws: it must exceed pin_length + 2 web_thickness = {:.4} m", t.pin_length + 2.0 * t.web_thickness)));
        }
        if !(self.flywheel_shaft_length() >= 0.0) {
            return Err(Inadmissible::new("flywheel_z", self.base.flywheel_z, format!("puts the flywheel inside the last throw: it must be at least mb1_z + cylinder_spacing = {:.4} m", self.base.mb1_z + self.spacing)));
        }
        if !(0.0..1.0).contains(&t.damping_ratio) {
            return Err(Inadmissible::new("torsion_damping_ratio", t.damping_ratio, "must be in [0, 1)"));
        }
        if let Some(d) = &t.damper {
            if !(d.inertia > 0.0 && d.inertia.is_finite()) {
                return Err(Inadmissible::new("damper_inertia", d.inertia, "must be positive (0 in the unit: no damper)"));
            }
            if let Some(k) = d.stiffness.filter(|k| !(*k > 0.0 && k.is_finite())) {
                return Err(Inadmissible::new("damper_stiffness", k, "must be positive"));
            }
            if let Some(c) = d.damping.filter(|c| !(*c >= 0.0 && c.is_finite())) {
                return Err(Inadmissible::new("damper_damping", c, "must not be negative"));
            }
        }
        if let Some(bending) = &self.bending {
            self.beam(bending)?;
            let fi = self.base.flywheel_inertia;
            if bending.flywheel_tilt {
                // the slope's mass is the diametral inertia; a tilting disc is axisymmetric
                if !(fi[0] > 0.0 && fi[0].is_finite()) {
                    return Err(Inadmissible::new("flywheel_ixx", fi[0], "must be positive with flywheel_tilt (the diametral inertia is the mass of the flywheel's slope)"));
                }
                if fi[1] != fi[0] {
                    return Err(Inadmissible::new("flywheel_iyy", fi[1], "must equal flywheel_ixx with flywheel_tilt (an axisymmetric flywheel)"));
                }
            }
        }
        let mut b = self.base.clone();
        // the single-cylinder checks; the bearing span of one throw is the spacing
        b.mb2_z = b.mb1_z + self.spacing;
        b.journal_initial = [[0.0; 2]; 2];
        b.flexible = false;
        b.validate()
    }

    /// Which coordinates are free.
    pub fn free(&self) -> [bool; NI] {
        let mut f = [false; NI];
        f[TH] = !self.base.prescribed_speed;
        for k in [X0, Y0, AX, AY] {
            f[k] = !self.base.ideal_bearings;
        }
        for c in 0..self.cylinders {
            f[xp(c)] = !self.base.ideal_piston_guide;
            f[gp(c)] = !self.base.ideal_piston_guide;
            f[be(c, 0)] = !self.base.ideal_big_end;
            f[be(c, 1)] = !self.base.ideal_big_end;
        }
        if self.torsion.coupling == TorsionCoupling::Coupled {
            for c in 0..self.cylinders {
                f[tw(c)] = true;
            }
            f[TW_RING] = self.torsion.damper.is_some();
        }
        // ideal bearings hold every journal on the axis; the flywheel's overhang still bends
        for k in 0..self.bearings() - 1 {
            for axis in 0..2 {
                f[bend(k, axis)] = self.bending.is_some() && (k == self.bearings() - 2 || !self.base.ideal_bearings);
            }
        }
        for axis in 0..2 {
            f[slope(axis)] = self.bending.is_some_and(|b| b.flywheel_tilt);
        }
        f
    }

    /// Pin height at TDC with centred journals, `sqrt((L + r)^2 - delta^2)`.
    pub fn pin_y_tdc(&self) -> f64 {
        self.base.pin_y_tdc()
    }
}

/// Mass properties of the rigid crank body (all crankshaft segments and the flywheel) in
/// the body frame, and with the crankshaft's bending its coupling.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CrankBody {
    pub mass: f64,
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, body frame.
    pub inertia: [[f64; 3]; 3],
    /// The beam condensed onto the interior journals and the flywheel ([`Inline::bending`]); `None`: rigid.
    pub bending: Option<CrankCoupling>,
    /// With the flywheel's tilt: the flywheel's own principal inertias `[J_d, J_d, J_p]`
    /// (kg m^2), its rotation a body of its own (docs/model.md section 4.10), and then not
    /// in [`Self::inertia`] (its mass is, and the parallel-axis part); `None`: the flywheel
    /// turns with the rigid body and its inertia is in [`Self::inertia`].
    pub flywheel_rotor: Option<[f64; 3]>,
    /// With the coupled torsion: the throws' segments as bodies of their own and the chain's
    /// springs and dashpots (then `mass`, `com` and `inertia` are the flywheel's alone);
    /// `None`: the superposed torsion, every segment in the one rigid body.
    #[serde(default)]
    pub twist: Option<CoupledTwist>,
}

/// The coupled torsion's bodies and forces (docs/model.md section 4.9): throw `c`'s segment
/// turns with `theta + phi_c`, the damper ring with `theta + psi`; the chain's stiffness and
/// damping matrices over those angles (the flywheel's row and column dropped: its angle is
/// `theta`, the twists' reference).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CoupledTwist {
    /// One segment's mass, kg.
    pub segment_mass: f64,
    /// Each segment's centre of mass (the rigid body's frame, turned back by its twist).
    pub segment_com: Vec<[f64; 3]>,
    /// Each segment's inertia tensor about its centre of mass, in that frame.
    pub segment_inertia: Vec<[[f64; 3]; 3]>,
    /// The coordinate of each of the chain's degrees of freedom but the flywheel, in the
    /// chain's order (the throws' [`tw`], the ring's [`TW_RING`]).
    pub coords: Vec<usize>,
    /// The chain's stiffness, N m/rad, and damping, N m s/rad, over `coords`.
    pub stiffness: Vec<Vec<f64>>,
    pub damping: Vec<Vec<f64>>,
    /// The damper ring's polar inertia, kg m^2 (0 without a damper).
    pub ring_inertia: f64,
}

impl CoupledTwist {
    /// The chain's strain energy at the state `q`, J: `phi^T K phi / 2`.
    pub fn energy(&self, q: &[f64]) -> f64 {
        let mut u = 0.0;
        for (a, &i) in self.coords.iter().enumerate() {
            for (b, &j) in self.coords.iter().enumerate() {
                u += 0.5 * q[i] * self.stiffness[a][b] * q[j];
            }
        }
        u
    }
}

/// A throw's crankshaft segment as a body of its own (the coupled torsion): its centre of
/// mass, its angular velocity in its own frame and its rotation matrix (values).
#[derive(Clone, Copy, Debug)]
pub struct Segment<const K: usize> {
    pub com: [JetK<K>; 3],
    pub w: [RateK<K>; 3],
    pub rot: [[f64; 3]; 3],
}

/// `(x, y)` of a body vector of the single-cylinder crank (throw along `+y`) turned to
/// the throw at `phi`: `(x cos phi + y sin phi, -x sin phi + y cos phi)`.
fn turn(phi: f64, x: f64, y: f64) -> (f64, f64) {
    let (s, c) = phi.sin_cos();
    (x * c + y * s, -x * s + y * c)
}

impl CrankBody {
    /// Sum of the segments (each the single-cylinder crankshaft turned to its throw, at
    /// `z_c`) and the flywheel, by the parallel-axis rule; the beam's coupling if `e` bends.
    pub fn of(e: &Inline) -> Result<CrankBody, String> {
        let p = &e.base;
        let mut parts: Vec<(f64, [f64; 3], [[f64; 3]; 3])> = Vec::new();
        for c in 0..e.cylinders {
            let phi = e.throw_angles[c];
            let (s, co) = phi.sin_cos();
            // R diag(I) R^T with R the turn (rows (c, s), (-s, c))
            let [ix, iy, iz] = p.crankshaft_inertia;
            let ixx = co * co * ix + s * s * iy;
            let iyy = s * s * ix + co * co * iy;
            let ixy = -co * s * ix + s * co * iy;
            parts.push((p.crankshaft_mass, e.segment_com(c), [[ixx, ixy, 0.0], [ixy, iyy, 0.0], [0.0, 0.0, iz]]));
        }
        let twist = match e.torsion.coupling {
            TorsionCoupling::Superposed => None,
            TorsionCoupling::Coupled => {
                // the segments leave the rigid body: each turns with its own throw
                let segments: Vec<_> = parts.drain(..).collect();
                let chain = e.torsion_model()?;
                let fw = chain.flywheel();
                let dofs: Vec<usize> = (0..chain.n()).filter(|&i| i != fw).collect();
                let coords = dofs.iter().map(|&i| if i < fw { tw(i) } else { TW_RING }).collect();
                let over = |m: &Vec<Vec<f64>>| dofs.iter().map(|&i| dofs.iter().map(|&j| m[i][j]).collect()).collect();
                Some(CoupledTwist {
                    segment_mass: p.crankshaft_mass,
                    segment_com: segments.iter().map(|s| s.1).collect(),
                    segment_inertia: segments.iter().map(|s| s.2).collect(),
                    coords,
                    stiffness: over(&chain.k),
                    damping: over(&chain.c),
                    ring_inertia: if chain.n() > fw + 1 { chain.inertia[fw + 1] } else { 0.0 },
                })
            }
        };
        let fi = p.flywheel_inertia;
        let flywheel_rotor = e.bending.is_some_and(|b| b.flywheel_tilt).then_some(fi);
        // a tilting flywheel's rotation is its own body's (assemble_into): only its mass here
        let own = if flywheel_rotor.is_some() { [0.0; 3] } else { fi };
        parts.push((p.flywheel_mass, [0.0, 0.0, e.flywheel_z()], [[own[0], 0.0, 0.0], [0.0, own[1], 0.0], [0.0, 0.0, own[2]]]));
        let mass: f64 = parts.iter().map(|p| p.0).sum();
        let mut com = [0.0; 3];
        for (m, c, _) in &parts {
            for k in 0..3 {
                com[k] += m * c[k] / mass;
            }
        }
        let mut inertia = [[0.0; 3]; 3];
        for (m, c, i) in &parts {
            let d = [c[0] - com[0], c[1] - com[1], c[2] - com[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            for a in 0..3 {
                for b in 0..3 {
                    inertia[a][b] += i[a][b] + m * (if a == b { d2 } else { 0.0 } - d[a] * d[b]);
                }
            }
        }
        let bending = match &e.bending {
            Some(b) => Some(CrankCoupling::of(&e.beam(b).map_err(|x| format!("parameter `{}` = {}: {}", x.parameter, x.value, x.reason))?, b.flywheel_tilt)?),
            None => None,
        };
        Ok(CrankBody { mass, com, inertia, bending, flywheel_rotor, twist })
    }
}

/// One cylinder's bodies at a state.
#[derive(Clone, Copy, Debug)]
pub struct Cylinder<const K: usize> {
    pub crank_pin: [JetK<K>; 2],
    pub pin: [JetK<K>; 2],
    pub e_top: JetK<K>,
    pub e_bot: JetK<K>,
    pub tilt: JetK<K>,
    pub rod_angle: JetK<K>,
    pub rod_com: [JetK<K>; 2],
    pub piston_com: [JetK<K>; 2],
    /// The crank-pin centre relative to the big-end eye in the rod frame (the big-end
    /// bearing's journal position; 0 with the ideal big end).
    pub big_end: [JetK<K>; 2],
    /// The crank pin's rotation relative to the rod, `w3 - phi'` (the big-end bearing's `omega`).
    pub big_end_omega: RateK<K>,
}

/// A mass of the crank body that its bending moves (a crankshaft segment, at its pin's
/// deflection, or the flywheel): the rigid body's point and the deflection `T d`.
#[derive(Clone, Copy, Debug)]
pub struct BentMass<const K: usize> {
    pub mass: f64,
    /// The mass's centre on the rigid crank body, global.
    pub rigid: [JetK<K>; 3],
    /// Its deflection by the bending, global X and Y.
    pub deflection: [JetK<K>; 2],
}

/// Everything about the bodies at one state.
#[derive(Clone, Debug)]
pub struct Kin<const K: usize> {
    pub journal: [[JetK<K>; 2]; MAX_BEARINGS],
    pub w: [RateK<K>; 3],
    pub crank_com: [JetK<K>; 3],
    /// The crank body's rotation matrix (values).
    pub rot: [[f64; 3]; 3],
    pub cyl: [Cylinder<K>; MAX_CYLINDERS],
    /// With bending: the segments and the flywheel (empty without: nothing allocated, so
    /// the rigid engine's state stays as small as it was).
    pub bent: Vec<BentMass<K>>,
    /// With bending: the bending coordinates of each plane in the coupling's order
    /// (interior journals, flywheel, with the tilt the flywheel's slope) `[x, y]`, m (rad).
    pub deflection: [[f64; 2]; MAX_TILT],
    /// With the flywheel's tilt: the flywheel's body-frame angular velocity (the rigid
    /// body's `w` plus `R^T` times the slopes' rotation's; empty without).
    pub flywheel_w: Vec<RateK<K>>,
    /// With the flywheel's tilt: its rotation matrix `S R` (values; the rigid body's without).
    pub flywheel_rot: [[f64; 3]; 3],
    /// With the coupled torsion: each throw's segment (empty without).
    pub seg: Vec<Segment<K>>,
    /// With the coupled torsion: the twist coordinates' values, [`tw`] and [`TW_RING`] from
    /// [`NI_BE`] on, rad.
    pub twist: [f64; MAX_CYLINDERS + 1],
}

impl<const K: usize> Kin<K> {
    /// Every body still at the origin: what [`kinematics_into`] fills (the absent
    /// cylinders and bearings stay so).
    pub fn blank() -> Kin<K> {
        let zero = JetK::<K>::c(0.0);
        let still = RateK::<K> { w: 0.0, g: [0.0; K], bias: 0.0 };
        let cylinder = Cylinder { crank_pin: [zero; 2], pin: [zero; 2], e_top: zero, e_bot: zero, tilt: zero, rod_angle: zero, rod_com: [zero; 2], piston_com: [zero; 2], big_end: [zero; 2], big_end_omega: still };
        Kin { journal: [[zero; 2]; MAX_BEARINGS], w: [still; 3], crank_com: [zero; 3], rot: [[0.0; 3]; 3], cyl: [cylinder; MAX_CYLINDERS], bent: Vec::new(), deflection: [[0.0; 2]; MAX_TILT], flywheel_w: Vec::new(), flywheel_rot: [[0.0; 3]; 3], seg: Vec::new(), twist: [0.0; MAX_CYLINDERS + 1] }
    }
}

/// `(j.sin(), j.cos())` from one sine and one cosine of the value (each of those calls
/// takes both): the same bits.
fn sin_cos<const K: usize>(j: JetK<K>) -> (JetK<K>, JetK<K>) {
    let (s, c) = j.v.sin_cos();
    (j.chain(s, c, -s), j.chain(c, -s, -c))
}

/// `R rho` for a constant body vector `rho`, its zero components skipped: the arithmetic of
/// [`super::model::rotate`] (the same terms in the same order, so the same bits) in plain
/// loops, which the compiler inlines into the kinematic map (`rotate`'s array `map` stayed a
/// call per component there: 4 % of the inline-4's step in the profile).
fn rotated<const K: usize>(r: &[[JetK<K>; 3]; 3], rho: [f64; 3]) -> [JetK<K>; 3] {
    let mut out = [JetK::<K>::c(0.0); 3];
    for (o, row) in out.iter_mut().zip(r) {
        for k in 0..3 {
            if rho[k] != 0.0 {
                *o = *o + row[k].scale(rho[k]);
            }
        }
    }
    out
}

/// The kinematic map; fails only if a rod cannot reach its pin.
pub fn kinematics<const K: usize>(e: &Inline, body: &CrankBody, q: &VecK<K>, v: &VecK<K>) -> Result<Kin<K>, String> {
    let mut kin = Kin::blank();
    kinematics_into(e, body, q, v, &mut kin)?;
    Ok(kin)
}

/// [`kinematics`] into `out`, a [`Kin::blank`] or the last result of this engine (its
/// absent cylinders and bearings are never written): no copy of the whole state, which
/// the integrator's evaluations would pay for at every Newton iteration. On `Err` `out`
/// is partly written.
pub fn kinematics_into<const K: usize>(e: &Inline, body: &CrankBody, q: &VecK<K>, v: &VecK<K>, out: &mut Kin<K>) -> Result<(), String> {
    let p = &e.base;
    let c = |k: usize| JetK::<K>::coord(k, q[k], v[k]);
    let th = c(TH);
    let (al, beta) = (c(AX), c(AY));
    let (x0, y0) = (c(X0), c(Y0));
    let sct = sin_cos(th);
    let sca = sin_cos(al);
    let scb = sin_cos(beta);
    let rot = rotation(sct, sca, scb);
    let point = |rho: [f64; 3]| {
        let r = rotated(&rot, rho);
        [x0 + r[0], y0 + r[1], r[2]]
    };
    let beam = body.bending.as_ref();
    if beam.is_some() && K < NI_BENT {
        return Err(format!("the bending crank train needs the first {NI_BENT} coordinates ({K} given)"));
    }
    if !p.ideal_big_end && K < NI_BE {
        return Err(format!("the crank train with floating big ends needs the first {NI_BE} coordinates ({K} given)"));
    }
    if K < rigid_coordinates(e.cylinders) {
        return Err(format!("the crank train of {} cylinders needs the first {} coordinates ({K} given)", e.cylinders, rigid_coordinates(e.cylinders)));
    }
    let twist = body.twist.as_ref();
    if twist.is_some() && K < NI {
        return Err(format!("the crank train with the coupled torsion needs all {NI} coordinates ({K} given)"));
    }
    // a node's deflection by the bending along `axis`: the transfer row times the
    // bending coordinates
    let deflect = |row: &[f64; MAX_TILT], axis: usize| {
        let mut j = JetK::<K>::c(0.0);
        let Some(b) = beam else { return j };
        for (k, t) in row.iter().enumerate().take(b.coordinates()) {
            let i = coordinate_index(b, k, axis);
            j.v += t * q[i];
            j.d += t * v[i];
            j.g[i] = *t;
        }
        j
    };
    let zero = JetK::<K>::c(0.0);
    for (j, jr) in out.journal.iter_mut().enumerate().take(e.bearings()) {
        let pt = point([0.0, 0.0, e.bearing_z(j)]);
        *jr = [pt[0], pt[1]];
        if beam.is_some() && j > 0 && j + 1 < e.bearings() {
            *jr = [pt[0] + c(bend(j - 1, 0)), pt[1] + c(bend(j - 1, 1))];
        }
    }
    let (ad, bd) = (RateK::<K>::coord(AX, v[AX]), RateK::<K>::coord(AY, v[AY]));
    let w1 = ad.times(sct.1) + bd.times(sca.1 * sct.0);
    let w2 = bd.times(sca.1 * sct.1) - ad.times(sct.0);
    let w3 = RateK::<K>::coord(TH, v[TH]) - bd.times(sca.0);
    let l = p.conrod_length;
    // the coupled torsion: throw c turns with theta + phi_c (R Rz(phi_c) = Ry Rx Rz(theta +
    // phi_c)), its segment a body of its own with that angle's angular velocity
    let crank_pin = |ci: usize| {
        let phi = e.throw_angles[ci];
        [p.crank_radius * phi.sin(), p.crank_radius * phi.cos(), e.throw_z(ci)]
    };
    let seg = &mut out.seg;
    seg.clear();
    let mut twisted_pin = [[zero; 3]; MAX_CYLINDERS];
    if let Some(t) = twist {
        for ci in 0..e.cylinders {
            let thc = th + c(tw(ci));
            let sc = sin_cos(thc);
            let rc = rotation(sc, sca, scb);
            let r = rotated(&rc, crank_pin(ci));
            twisted_pin[ci] = [x0 + r[0], y0 + r[1], r[2]];
            let r = rotated(&rc, t.segment_com[ci]);
            let w3c = RateK::<K>::coord(TH, v[TH]) + RateK::<K>::coord(tw(ci), v[tw(ci)]) - bd.times(sca.0);
            seg.push(Segment { com: [x0 + r[0], y0 + r[1], r[2]], w: [ad.times(sc.1) + bd.times(sca.1 * sc.0), bd.times(sca.1 * sc.1) - ad.times(sc.0), w3c], rot: rc.map(|r| r.map(|x| x.v)) });
        }
    }
    for (ci, cy) in out.cyl.iter_mut().enumerate().take(e.cylinders) {
        let mut cp = if twist.is_some() { twisted_pin[ci] } else { point(crank_pin(ci)) };
        if let Some(b) = beam {
            let row = b.pin(ci);
            cp[0] = cp[0] + deflect(&row, 0);
            cp[1] = cp[1] + deflect(&row, 1);
        }
        let px = c(xp(ci)) + JetK::<K>::c(-p.crank_offset);
        // the rod closes its loop from its big-end eye: the crank pin with the ideal big
        // end, E = B - e floating (docs/model.md section 4.7)
        let ecc = if p.ideal_big_end { [zero; 2] } else { [c(be(ci, 0)), c(be(ci, 1))] };
        let eye = if p.ideal_big_end { [cp[0], cp[1]] } else { big_end_eye([cp[0], cp[1]], ecc) };
        let dx = px - eye[0];
        let rod = rigid_rod(eye, dx, l, p.conrod_com_from_big_end).ok_or_else(|| format!("the connecting rod of cylinder {} cannot reach the pin (lateral distance {:.6e} m >= L)", ci + 1, dx.v))?;
        let py = eye[1] + rod.rise;
        let g = c(gp(ci));
        let (sg, cg) = sin_cos(g);
        *cy = Cylinder {
            crank_pin: [cp[0], cp[1]],
            pin: [px, py],
            e_top: c(xp(ci)) - sg.scale(p.skirt_top_above_pin),
            e_bot: c(xp(ci)) + sg.scale(p.skirt_bottom_below_pin),
            tilt: g,
            rod_angle: rod.angle,
            rod_com: rod.com,
            piston_com: [px - sg.scale(p.piston_com_above_pin), py + cg.scale(p.piston_com_above_pin)],
            big_end: if p.ideal_big_end { [zero; 2] } else { in_rod_frame(ecc, rod.angle) },
            big_end_omega: w3 - RateK::of(rod.angle),
        };
    }
    let bent = &mut out.bent;
    bent.clear();
    let mut deflection = [[0.0; 2]; MAX_TILT];
    let vals = rot.map(|r| r.map(|x| x.v));
    out.flywheel_w.clear();
    out.flywheel_rot = vals;
    if let Some(b) = beam {
        let moved = |mass: f64, rho: [f64; 3], row: &[f64; MAX_TILT]| BentMass { mass, rigid: point(rho), deflection: [deflect(row, 0), deflect(row, 1)] };
        for ci in 0..e.cylinders {
            let mut m = moved(p.crankshaft_mass, e.segment_com(ci), &b.pin(ci));
            if let Some(sg) = out.seg.get(ci) {
                // the coupled torsion: the segment's own (twisted) centre
                m.rigid = sg.com;
            }
            bent.push(m);
        }
        let mut flywheel = [0.0; MAX_TILT];
        flywheel[b.flywheel()] = 1.0;
        bent.push(moved(p.flywheel_mass, [0.0, 0.0, e.flywheel_z()], &flywheel));
        for (k, d) in deflection.iter_mut().enumerate().take(b.coordinates()) {
            *d = [q[coordinate_index(b, k, 0)], q[coordinate_index(b, k, 1)]];
        }
        if b.flywheel_slope().is_some() {
            // the flywheel turned by its slopes: S = Ry(a) Rx(b), a = dx/dz, b = -dy/dz, whose
            // axis S e_z = (sin a cos b, -sin b, cos a cos b) is (dx/dz, dy/dz, 1) to first
            // order; S's body-frame angular velocity (b', a' cos b, -a' sin b) (the rigid
            // body's formula at theta = 0); the flywheel's, of S R, is w + R^T (that)
            let a = c(slope(0));
            let bb = -c(slope(1));
            let (sa, ca) = sin_cos(a);
            let (sb, cb) = sin_cos(bb);
            let (ar, br) = (RateK::<K>::coord(slope(0), v[slope(0)]), RateK::<K>::coord(slope(1), v[slope(1)]));
            let zero_rate = RateK::<K> { w: 0.0, g: [0.0; K], bias: 0.0 };
            let u = [zero_rate - br, ar.times(cb), zero_rate - ar.times(sb)];
            let w = [w1, w2, w3];
            for i in 0..3 {
                let mut wi = w[i];
                for (j, uj) in u.iter().enumerate() {
                    wi = wi + uj.times(rot[j][i]);
                }
                out.flywheel_w.push(wi);
            }
            let s = [[ca.v, sa.v * sb.v, sa.v * cb.v], [0.0, cb.v, -sb.v], [-sa.v, ca.v * sb.v, ca.v * cb.v]];
            out.flywheel_rot = [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| s[i][k] * vals[k][j]).sum()));
        }
    }
    out.w = [w1, w2, w3];
    out.crank_com = point(body.com);
    out.rot = vals;
    out.deflection = deflection;
    if twist.is_some() {
        out.twist.copy_from_slice(&q[NI_BE..NI]);
    }
    Ok(())
}

/// The force inputs.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct CylLoads {
    pub f_gas: f64,
    /// Skirt normal forces `[tt, ta, bt, ba]`.
    pub skirt: [f64; 4],
    pub skirt_friction: f64,
    pub ring_friction: f64,
    /// Big-end bearing inputs `[fx, fy, torque]`: the film force on the crank pin in the
    /// rod frame and its torque on the pin about +Z, as the single-cylinder model's
    /// `be_fx, be_fy, be_torque` (ignored with the ideal big end).
    pub big_end: [f64; 3],
}

/// Main-bearing inputs `[fx, fy, torque]`.
pub type BearingLoads = [f64; 3];

/// All inputs at one instant.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct InlineLoads {
    pub cyl: [CylLoads; MAX_CYLINDERS],
    pub mb: [BearingLoads; MAX_BEARINGS],
}

/// Number of scalar inputs ([`InlineLoads::from_array`] order: per cylinder `f_gas`,
/// `skirt_f_tt, ta, bt, ba`, `skirt_friction`, `ring_friction`; then per bearing `fx, fy,
/// torque`; then per cylinder its big end's `fx, fy, torque`).
pub const N_INPUTS: usize = 7 * MAX_CYLINDERS + 3 * MAX_BEARINGS + 3 * MAX_CYLINDERS;
/// Index of cylinder `c`'s (0-based) big-end inputs `fx, fy, torque` in the input array.
pub const fn big_end_input(c: usize) -> usize {
    7 * MAX_CYLINDERS + 3 * MAX_BEARINGS + 3 * c
}

impl InlineLoads {
    pub fn from_array(a: &[f64; N_INPUTS]) -> InlineLoads {
        let mut l = InlineLoads::default();
        for c in 0..MAX_CYLINDERS {
            let s = &a[7 * c..7 * c + 7];
            let b = &a[big_end_input(c)..big_end_input(c) + 3];
            l.cyl[c] = CylLoads { f_gas: s[0], skirt: [s[1], s[2], s[3], s[4]], skirt_friction: s[5], ring_friction: s[6], big_end: [b[0], b[1], b[2]] };
        }
        for j in 0..MAX_BEARINGS {
            let s = &a[7 * MAX_CYLINDERS + 3 * j..7 * MAX_CYLINDERS + 3 * j + 3];
            l.mb[j] = [s[0], s[1], s[2]];
        }
        l
    }
}

/// The inputs over a macro step: values and up to three derivatives (Taylor polynomial).
#[derive(Clone, Debug, PartialEq)]
pub struct InlinePath {
    pub value: [f64; N_INPUTS],
    pub derivatives: [[f64; 3]; N_INPUTS],
}

impl InlinePath {
    pub fn held(value: [f64; N_INPUTS]) -> InlinePath {
        InlinePath { value, derivatives: [[0.0; 3]; N_INPUTS] }
    }
    pub fn array_at(&self, tau: f64) -> [f64; N_INPUTS] {
        let mut a = [0.0; N_INPUTS];
        for i in 0..N_INPUTS {
            let d = &self.derivatives[i];
            a[i] = self.value[i] + tau * (d[0] + tau / 2.0 * (d[1] + tau / 3.0 * d[2]));
        }
        a
    }
    pub fn at(&self, tau: f64) -> InlineLoads {
        InlineLoads::from_array(&self.array_at(tau))
    }
}

/// Linearised coupling forces (interface Jacobians) per bearing and per skirt.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct InlineLin {
    pub mb: [Option<Linear2>; MAX_BEARINGS],
    pub skirt: [Option<Linear2>; MAX_CYLINDERS],
    /// On each floating big end's film force (rod frame) against its rod-frame
    /// eccentricity [`Cylinder::big_end`].
    pub be: [Option<Linear2>; MAX_CYLINDERS],
}

/// Interface partials as the master passes them: `mb[j][a][b]` (force `a` in `fx, fy`
/// by `b` in `x, y, vx, vy`), `skirt[c][f][b]` (`f` in `tt, ta, bt, ba` by `b` in
/// `e_top, e_bot, de_top, de_bot`), `be[c][a][b]` (big-end force `a` in `fx, fy` by `b` in
/// `x, y, vx, vy`, rod frame), as [`super::sim::InterfacePartials`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InlinePartials {
    pub mb: [[[f64; 4]; 2]; MAX_BEARINGS],
    pub skirt: [[[f64; 4]; 4]; MAX_CYLINDERS],
    pub be: [[[f64; 4]; 2]; MAX_CYLINDERS],
}

/// The equations of motion at one state.
#[derive(Clone, Debug)]
pub struct Asm<const K: usize> {
    pub m: MatK<K>,
    pub h: VecK<K>,
    pub q: VecK<K>,
    pub k: MatK<K>,
    pub c: MatK<K>,
    pub load_torque: f64,
    pub power: [f64; NW],
    /// Net lateral skirt forces `[top, bottom]` per cylinder (inputs and linearisation).
    pub skirt_lateral: [[f64; 2]; MAX_CYLINDERS],
    /// Journal forces of the linearisation per bearing.
    pub journal_linear: [[f64; 2]; MAX_BEARINGS],
    /// Film force on each crank pin, rod frame (inputs and linearisation; 0 ideal).
    pub big_end_force: [[f64; 2]; MAX_CYLINDERS],
}

/// `m += s a b^T`, over the nonzero entries of `a` and `b` only (the gradients are
/// sparse: a body's jets depend on a few coordinates). Bit for bit the full sum: a skipped
/// term is a zero, and adding a zero leaves an entry as it is unless the entry is -0, which
/// none is (the matrices start at +0 and only ever have terms added, and a sum that starts
/// at +0 is never -0 in round-to-nearest). Assumes `s a_i` finite (an infinite one times a
/// zero would have made a NaN).
fn outer<const K: usize>(m: &mut MatK<K>, s: f64, a: &[f64; K], b: &[f64; K]) {
    let mut nonzero = [0usize; K];
    let mut n = 0;
    for (j, &x) in b.iter().enumerate() {
        if x != 0.0 {
            nonzero[n] = j;
            n += 1;
        }
    }
    for i in 0..K {
        if a[i] == 0.0 {
            continue;
        }
        let sa = s * a[i];
        for &j in &nonzero[..n] {
            m[i][j] += sa * b[j];
        }
    }
}
/// The entries at which any of a few gradients is nonzero, in increasing order: where a
/// body's outer products can be nonzero.
struct Support<const K: usize> {
    at: [usize; K],
    n: usize,
}

impl<const K: usize> Support<K> {
    fn of<const V: usize>(vecs: [&[f64; K]; V]) -> Support<K> {
        let mut at = [0usize; K];
        let mut n = 0;
        for i in 0..K {
            if vecs.iter().any(|v| v[i] != 0.0) {
                at[n] = i;
                n += 1;
            }
        }
        Support { at, n }
    }
}

/// `m += s_1 a_1 b_1^T + s_2 a_2 b_2^T + ...` with the term `(s, a, b)` the scale and the
/// indices into `vecs` of its two gradients: every entry gets its terms in their order,
/// so bit for bit the [`outer`] calls one after another (a term that `outer` skips for a
/// zero factor is a zero here, which leaves the entry as it is, by the argument there), in
/// one pass over the rows and columns of `over`, the [`Support`] of `vecs` (a term outside
/// it is a zero too). The distinct gradients are scanned once, whatever the number of terms
/// (the body's rotation has nine terms of three gradients, a linear force's `k` and `c` both
/// the same two: [`linear`] scans them once for both).
fn outer_terms<const K: usize, const V: usize, const T: usize>(m: &mut MatK<K>, over: &Support<K>, vecs: [&[f64; K]; V], terms: [(f64, usize, usize); T]) {
    let at = &over.at[..over.n];
    let mut sa = [0.0; T];
    for &i in at {
        for (x, t) in sa.iter_mut().zip(&terms) {
            *x = t.0 * vecs[t.1][i];
        }
        let row = &mut m[i];
        for &j in at {
            let mut x = row[j];
            for (s, t) in sa.iter().zip(&terms) {
                x += s * vecs[t.2][j];
            }
            row[j] = x;
        }
    }
}

/// [`outer_terms`] over the [`Support`] of `vecs`.
fn outer_sum<const K: usize, const V: usize, const T: usize>(m: &mut MatK<K>, vecs: [&[f64; K]; V], terms: [(f64, usize, usize); T]) {
    outer_terms(m, &Support::of(vecs), vecs, terms);
}

fn axpy<const K: usize>(x: &mut VecK<K>, s: f64, a: &[f64; K]) {
    for i in 0..K {
        x[i] += s * a[i];
    }
}
fn linear<const K: usize>(e: &Linear2, x: [&JetK<K>; 2], out: &mut Asm<K>, jac: bool) -> [f64; 2] {
    let f = e.force(x);
    for a in 0..2 {
        axpy(&mut out.q, f[a], &x[a].g);
    }
    if jac {
        let g = [&x[0].g, &x[1].g];
        let over = Support::of(g);
        outer_terms(&mut out.k, &over, g, [(-e.k[0][0], 0, 0), (-e.k[0][1], 0, 1), (-e.k[1][0], 1, 0), (-e.k[1][1], 1, 1)]);
        outer_terms(&mut out.c, &over, g, [(-e.c[0][0], 0, 0), (-e.c[0][1], 0, 1), (-e.c[1][0], 1, 0), (-e.c[1][1], 1, 1)]);
    }
    f
}

/// A rigid body's rotation in the equations of motion, `I` its inertia tensor in the frame
/// of its angular velocity `w`: `J_w^T (I w_bias + w x I w)` into `h` and `J_w^T I J_w` into
/// `M`, the terms `(a, b)` in order (a zero inertia adds zeros). The crank body and, with the
/// coupled twist, each crankshaft segment.
fn rotation_terms<const K: usize>(ib: &[[f64; 3]; 3], wr: &[RateK<K>; 3], out: &mut Asm<K>) {
    let w = [wr[0].w, wr[1].w, wr[2].w];
    let iw = [0, 1, 2].map(|a| ib[a][0] * w[0] + ib[a][1] * w[1] + ib[a][2] * w[2]);
    let gyro = [w[1] * iw[2] - w[2] * iw[1], w[2] * iw[0] - w[0] * iw[2], w[0] * iw[1] - w[1] * iw[0]];
    for a in 0..3 {
        let ibias = ib[a][0] * wr[0].bias + ib[a][1] * wr[1].bias + ib[a][2] * wr[2].bias;
        axpy(&mut out.h, ibias + gyro[a], &wr[a].g);
    }
    let wg = [&wr[0].g, &wr[1].g, &wr[2].g];
    outer_sum(&mut out.m, wg, [0, 1, 2, 3, 4, 5, 6, 7, 8].map(|ab| (ib[ab / 3][ab % 3], ab / 3, ab % 3)));
}

/// A rigid body's rate of angular momentum in its own frame at the accelerations `acc`,
/// `I w' + w x I w` ([`rotation_terms`]' body; the outputs' shaking moment).
fn momentum_rate<const K: usize>(ib: &[[f64; 3]; 3], wr: &[RateK<K>; 3], acc: &VecK<K>) -> [f64; 3] {
    let w = [wr[0].w, wr[1].w, wr[2].w];
    let wd = wr.map(|r| r.bias + (0..K).map(|k| r.g[k] * acc[k]).sum::<f64>());
    let iw = [0, 1, 2].map(|a| ib[a][0] * w[0] + ib[a][1] * w[1] + ib[a][2] * w[2]);
    [0, 1, 2].map(|a| ib[a][0] * wd[0] + ib[a][1] * wd[1] + ib[a][2] * wd[2] + [w[1] * iw[2] - w[2] * iw[1], w[2] * iw[0] - w[0] * iw[2], w[0] * iw[1] - w[1] * iw[0]][a])
}

impl<const K: usize> Asm<K> {
    /// All zero.
    pub fn blank() -> Asm<K> {
        Asm {
            m: [[0.0; K]; K],
            h: [0.0; K],
            q: [0.0; K],
            k: [[0.0; K]; K],
            c: [[0.0; K]; K],
            load_torque: 0.0,
            power: [0.0; NW],
            skirt_lateral: [[0.0; 2]; MAX_CYLINDERS],
            journal_linear: [[0.0; 2]; MAX_BEARINGS],
            big_end_force: [[0.0; 2]; MAX_CYLINDERS],
        }
    }
}

/// Assemble `M`, `h`, `Q` (and with `jac` Newton's `k`, `c`).
pub fn assemble<const K: usize>(e: &Inline, body: &CrankBody, kin: &Kin<K>, v: &VecK<K>, loads: &InlineLoads, lin: &InlineLin, jac: bool) -> Asm<K> {
    let mut out = Asm::blank();
    assemble_into(e, body, kin, v, loads, lin, jac, &mut out);
    out
}

/// [`assemble`] into `out`, any earlier result (no copy of the matrices out of the
/// call); `k` and `c` are written only with `jac` (otherwise left as they were).
#[allow(clippy::too_many_arguments)]
pub fn assemble_into<const K: usize>(e: &Inline, body: &CrankBody, kin: &Kin<K>, v: &VecK<K>, loads: &InlineLoads, lin: &InlineLin, jac: bool, out: &mut Asm<K>) {
    let p = &e.base;
    out.m = [[0.0; K]; K];
    out.h = [0.0; K];
    out.q = [0.0; K];
    if jac {
        out.k = [[0.0; K]; K];
        out.c = [[0.0; K]; K];
    }
    out.load_torque = 0.0;
    out.power = [0.0; NW];
    out.skirt_lateral = [[0.0; 2]; MAX_CYLINDERS];
    out.journal_linear = [[0.0; 2]; MAX_BEARINGS];
    out.big_end_force = [[0.0; 2]; MAX_CYLINDERS];
    let g = p.gravity;
    // a translating mass's share of h and q (its share of M by outer_terms, once for all
    // its components)
    let trans = |m: f64, comps: &[JetK<K>], out: &mut Asm<K>| {
        for (i, c) in comps.iter().enumerate() {
            axpy(&mut out.h, m * c.dd, &c.g);
            if i == 1 {
                axpy(&mut out.q, -m * g, &c.g);
            }
        }
    };
    let cc = &kin.crank_com;
    outer_sum(&mut out.m, [&cc[0].g, &cc[1].g, &cc[2].g], [(body.mass, 0, 0), (body.mass, 1, 1), (body.mass, 2, 2)]);
    trans(body.mass, &kin.crank_com, out);
    // crank body rotation with the full inertia tensor
    rotation_terms(&body.inertia, &kin.w, out);
    if let Some(t) = &body.twist {
        // the coupled torsion: each segment a rigid body of its own (translation, and its
        // rotation with its inertia tensor and its own angular velocity), the ring's polar
        // inertia at theta + psi, the chain's springs and dashpots on the twists
        for (ci, sg) in kin.seg.iter().enumerate() {
            let m = t.segment_mass;
            outer_sum(&mut out.m, [&sg.com[0].g, &sg.com[1].g, &sg.com[2].g], [(m, 0, 0), (m, 1, 1), (m, 2, 2)]);
            trans(m, &sg.com, out);
            rotation_terms(&t.segment_inertia[ci], &sg.w, out);
        }
        if t.ring_inertia > 0.0 {
            let ring = ring_rate(kin, v);
            outer(&mut out.m, t.ring_inertia, &ring.g, &ring.g);
            axpy(&mut out.h, t.ring_inertia * ring.bias, &ring.g);
        }
        for (a, &i) in t.coords.iter().enumerate() {
            for (b, &j) in t.coords.iter().enumerate() {
                let damping = t.damping[a][b] * v[j];
                out.q[i] -= t.stiffness[a][b] * kin.twist[j - NI_BE] + damping;
                out.power[W_TORSION] -= v[i] * damping;
                if jac {
                    out.k[i][j] -= t.stiffness[a][b];
                    out.c[i][j] -= t.damping[a][b];
                }
            }
        }
    }
    if let Some(beam) = &body.bending {
        // the bent masses: what their deflection adds to the rigid body's kinetic energy,
        // m (r' . d' + d' . d' / 2), and their weight on it (d'' = 0 along the coordinates:
        // the transfer is constant)
        for bm in &kin.bent {
            for (r, d) in bm.rigid.iter().zip(&bm.deflection) {
                outer(&mut out.m, bm.mass, &r.g, &d.g);
                outer(&mut out.m, bm.mass, &d.g, &r.g);
                outer(&mut out.m, bm.mass, &d.g, &d.g);
                axpy(&mut out.h, bm.mass * r.dd, &d.g);
            }
            axpy(&mut out.q, -bm.mass * g, &bm.deflection[1].g);
        }
        // the beam's elastic force -K_r d in each plane
        for axis in 0..2 {
            for k in 0..beam.coordinates() {
                let row = coordinate_index(beam, k, axis);
                for l in 0..beam.coordinates() {
                    let stiffness = beam.stiffness(k, l);
                    out.q[row] -= stiffness * kin.deflection[l][axis];
                    if jac {
                        out.k[row][coordinate_index(beam, l, axis)] -= stiffness;
                    }
                }
            }
        }
        // the tilting flywheel's rotation, a body of its own with its principal inertias:
        // J_f^T (I w_f_bias + w_f x I w_f) and J_f^T I J_f, as the rigid body's above
        if let (Some(fi), [f0, f1, f2]) = (&body.flywheel_rotor, kin.flywheel_w.as_slice()) {
            let wf = [f0.w, f1.w, f2.w];
            let iw = [fi[0] * wf[0], fi[1] * wf[1], fi[2] * wf[2]];
            let gyro = [wf[1] * iw[2] - wf[2] * iw[1], wf[2] * iw[0] - wf[0] * iw[2], wf[0] * iw[1] - wf[1] * iw[0]];
            for (a, r) in [f0, f1, f2].into_iter().enumerate() {
                axpy(&mut out.h, fi[a] * r.bias + gyro[a], &r.g);
            }
            outer_sum(&mut out.m, [&f0.g, &f1.g, &f2.g], [(fi[0], 0, 0), (fi[1], 1, 1), (fi[2], 2, 2)]);
        }
    }
    for ci in 0..e.cylinders {
        let cy = &kin.cyl[ci];
        let l = &loads.cyl[ci];
        // the rod's and the piston's translation and rotation, in this order
        let (rc, pc, ra, tl) = (&cy.rod_com, &cy.piston_com, &cy.rod_angle.g, &cy.tilt.g);
        outer_sum(&mut out.m, [&rc[0].g, &rc[1].g, &pc[0].g, &pc[1].g, ra, tl], [(p.conrod_mass, 0, 0), (p.conrod_mass, 1, 1), (p.piston_mass, 2, 2), (p.piston_mass, 3, 3), (p.conrod_inertia, 4, 4), (p.piston_inertia, 5, 5)]);
        trans(p.conrod_mass, &cy.rod_com, out);
        trans(p.piston_mass, &cy.piston_com, out);
        for (inertia, a) in [(p.conrod_inertia, &cy.rod_angle), (p.piston_inertia, &cy.tilt)] {
            axpy(&mut out.h, inertia * a.dd, &a.g);
        }
        let fy = -l.f_gas + l.skirt_friction + l.ring_friction;
        axpy(&mut out.q, fy, &cy.pin[1].g);
        let pin_v = cy.pin[1].d;
        out.power[W_GAS] -= l.f_gas * pin_v;
        out.power[W_RING] += l.ring_friction * pin_v;
        out.power[W_SKIRT] += l.skirt_friction * pin_v;
        let [tt, ta, bt, ba] = l.skirt;
        let mut lat = [ta - tt, ba - bt];
        axpy(&mut out.q, lat[0], &cy.e_top.g);
        axpy(&mut out.q, lat[1], &cy.e_bot.g);
        out.power[W_SKIRT] += lat[0] * cy.e_top.d + lat[1] * cy.e_bot.d;
        if let Some(s) = &lin.skirt[ci] {
            let f = linear(s, [&cy.e_top, &cy.e_bot], out, jac);
            lat[0] += f[0];
            lat[1] += f[1];
            out.power[W_SKIRT] += f[0] * cy.e_top.d + f[1] * cy.e_bot.d;
        }
        out.skirt_lateral[ci] = lat;
        if !p.ideal_big_end {
            // the film force on the pin relative to the eye (rod frame) works through the
            // rod-frame eccentricity, the torque through w3 - phi' (pin + T, rod - T - (e x F)_z;
            // docs/model.md section 4.7, as the single-cylinder model)
            let ecc = [&cy.big_end[0], &cy.big_end[1]];
            let [bfx, bfy, torque] = l.big_end;
            let mut f = [bfx, bfy];
            axpy(&mut out.q, f[0], &ecc[0].g);
            axpy(&mut out.q, f[1], &ecc[1].g);
            if let Some(b) = &lin.be[ci] {
                let fl = linear(b, ecc, out, jac);
                f[0] += fl[0];
                f[1] += fl[1];
            }
            out.big_end_force[ci] = f;
            let rel = &cy.big_end_omega;
            axpy(&mut out.q, torque, &rel.g);
            out.power[W_BE] += f[0] * ecc[0].d + f[1] * ecc[1].d + torque * rel.w;
        }
    }
    let axis = &kin.w[2];
    let mut torque = 0.0;
    for j in 0..e.bearings() {
        let [fx, fy, t] = loads.mb[j];
        let jx = [&kin.journal[j][0], &kin.journal[j][1]];
        axpy(&mut out.q, fx, &jx[0].g);
        axpy(&mut out.q, fy, &jx[1].g);
        if kin.seg.is_empty() {
            out.power[W_MB] += fx * jx[0].d + fy * jx[1].d + t * axis.w;
            torque += t;
        } else {
            // the coupled torsion: the friction torque on the throws beside the bearing
            out.power[W_MB] += fx * jx[0].d + fy * jx[1].d;
            for (share, on) in bearing_torque_shares(j) {
                let w3 = if on < e.cylinders { &kin.seg[on].w[2] } else { axis };
                axpy(&mut out.q, share * t, &w3.g);
                out.power[W_MB] += share * t * w3.w;
            }
        }
        if let Some(b) = &lin.mb[j] {
            let f = linear(b, jx, out, jac);
            out.journal_linear[j] = f;
            out.power[W_MB] += f[0] * jx[0].d + f[1] * jx[1].d;
        }
    }
    let (tl, dtl) = p.load.eval(v[TH]);
    out.load_torque = tl;
    axpy(&mut out.q, torque - tl, &axis.g);
    out.power[W_LOAD] = -tl * axis.w;
    if jac {
        let mut e_th = [0.0; K];
        e_th[TH] = 1.0;
        outer(&mut out.c, dtl, &axis.g, &e_th);
    }
}

/// Where main bearing `j`'s friction torque acts with the coupled torsion, `(share, throw)`
/// (`throw = cylinders`: the flywheel, i.e. the rigid body): the front bearing on throw 1,
/// an interior bearing half on each throw beside it, the rear bearing half on the last
/// throw and half on the flywheel (as the superposed torsion's forcing shares it).
pub fn bearing_torque_shares(j: usize) -> [(f64, usize); 2] {
    if j == 0 {
        [(1.0, 0), (0.0, 0)]
    } else {
        [(0.5, j - 1), (0.5, j)]
    }
}

/// The damper ring's rotation rate with the coupled torsion: the rigid body's `w3` plus `psi'`.
fn ring_rate<const K: usize>(kin: &Kin<K>, v: &VecK<K>) -> RateK<K> {
    kin.w[2] + RateK::<K>::coord(TW_RING, v[TW_RING])
}

/// Accelerations (0 on locked coordinates) and reactions `M a + h - Q` on locked rows.
pub fn solve<const K: usize>(free: &[bool; NI], a: &Asm<K>) -> Result<(VecK<K>, VecK<K>), String> {
    let lu = mass_lu(free, a)?;
    Ok(solve_factored(free, a, lu.as_ref()))
}

/// The free coordinates among the first `K` (no allocation: this runs at every output
/// evaluation) and their count.
fn free_coordinates<const K: usize>(free: &[bool; NI]) -> ([usize; K], usize) {
    let mut free_at = [0usize; K];
    let mut n = 0;
    for i in 0..K {
        free_at[n] = i;
        n += free[i] as usize;
    }
    (free_at, n)
}

/// The LU factors of the mass matrix `a.m` on the free coordinates (`None` when none is
/// free). The mass matrix depends on the state alone, so these factors serve every
/// evaluation at one state whatever its inputs ([`StateCache`]).
pub fn mass_lu<const K: usize>(free: &[bool; NI], a: &Asm<K>) -> Result<Option<LuK<K>>, String> {
    let (free_at, n) = free_coordinates::<K>(free);
    if n == 0 {
        return Ok(None);
    }
    let idx = &free_at[..n];
    let mut m = [[0.0; K]; K];
    for (r, &i) in idx.iter().enumerate() {
        for (c, &j) in idx.iter().enumerate() {
            m[r][c] = a.m[i][j];
        }
    }
    LuK::factor(&m, n).map(Some).map_err(|_| "singular mass matrix".to_string())
}

/// [`solve`] with the mass matrix's factors `lu` ([`mass_lu`] of `a`, or of an assembly at
/// the same state: the same factors bit for bit).
pub fn solve_factored<const K: usize>(free: &[bool; NI], a: &Asm<K>, lu: Option<&LuK<K>>) -> (VecK<K>, VecK<K>) {
    let (free_at, n) = free_coordinates::<K>(free);
    let idx = &free_at[..n];
    let mut acc = [0.0; K];
    if let Some(lu) = lu.filter(|_| n > 0) {
        let mut f = [0.0; K];
        for (r, &i) in idx.iter().enumerate() {
            f[r] = a.q[i] - a.h[i];
        }
        let x = lu.solve(&f);
        for (r, &i) in idx.iter().enumerate() {
            acc[i] = x[r];
        }
    }
    let mut res = [0.0; K];
    for i in 0..K {
        if !free[i] {
            let mut s = a.h[i] - a.q[i];
            for j in 0..K {
                s += a.m[i][j] * acc[j];
            }
            res[i] = s;
        }
    }
    (acc, res)
}

fn accel<const K: usize>(j: &JetK<K>, acc: &VecK<K>) -> f64 {
    j.dd + (0..K).map(|k| j.g[k] * acc[k]).sum::<f64>()
}

/// Per-cylinder outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CylOut {
    /// The cylinder's cycle angle `theta - fire_c` (0 at its firing TDC).
    pub theta: f64,
    pub piston_y: f64,
    pub piston_s: f64,
    pub piston_v: f64,
    pub piston_a: f64,
    /// Rigid slider-crank acceleration at the cylinder's crank angle and speed.
    pub piston_a_kinematic: f64,
    pub e_top: f64,
    pub e_bot: f64,
    pub de_top: f64,
    pub de_bot: f64,
    pub tilt: f64,
    /// The big-end bearing's journal kinematics in the rod frame: the crank-pin centre
    /// relative to the eye `[x, y]` and its rates (0 with the ideal big end), and the
    /// pin's rotation relative to the rod `w3 - phi'` (docs/model.md section 4.7).
    pub big_end: [f64; 2],
    pub big_end_v: [f64; 2],
    pub big_end_omega: f64,
    /// The big end's film force on the pin, rod frame (inputs and linearisation; 0 ideal).
    pub big_end_force: [f64; 2],
}

/// Everything the unit reports.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InlineOutputs {
    pub theta: f64,
    pub omega: f64,
    pub cyl: [CylOut; MAX_CYLINDERS],
    /// Journal centres `[x, y]` and velocities per bearing.
    pub mb: [[f64; 2]; MAX_BEARINGS],
    pub mb_v: [[f64; 2]; MAX_BEARINGS],
    /// The block's shaking force `-sum m a` (global X, Y), N.
    pub shaking_force: [f64; 2],
    /// The block's shaking moment about the crank axis point midway between the outer
    /// main bearings: `-(sum (r x m a) + dL_rot/dt)`, global X (pitch), Y (yaw), Z (roll), N m.
    pub shaking_moment: [f64; 3],
    pub kinetic_energy: f64,
    pub potential_energy: f64,
    pub load_torque: f64,
    pub drive_torque: f64,
    pub work: [f64; NW],
    /// Twist of each throw against the flywheel, rad (+: the throw ahead in rotation).
    pub throw_twist: [f64; MAX_CYLINDERS],
    /// Twist of the front throw against the flywheel, rad, and its rate, rad/s.
    pub twist: f64,
    pub twist_rate: f64,
    /// Twist of the damper ring against the front throw, rad (0 without damper).
    pub damper_twist: f64,
    /// Kinetic and elastic energy of the twist, J, and the work done on it by the
    /// throws' torques, J (equal without damping).
    pub torsion_energy: f64,
    pub torsion_work: f64,
    /// Strain energy of the crankshaft's bending, J (0 rigid; part of `potential_energy`).
    pub bending_energy: f64,
    /// The flywheel's slope `[dx/dz, dy/dz]` relative to the rigid body's axis, rad (0
    /// without the tilt).
    pub flywheel_slope: [f64; 2],
}

/// The stepped inline crank train: state and everything to continue bit-identically.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct InlineTrain {
    pub engine: Inline,
    pub body: CrankBody,
    #[serde(with = "state_vector")]
    pub q: VecI,
    #[serde(with = "state_vector")]
    pub v: VecI,
    pub integrator: TrBdf2,
    pub tol: Tolerances,
    pub lin: InlineLin,
    pub work: [f64; NW],
    /// The torsional chain and its state, superposed on the rigid rotation.
    pub torsion: Torsion,
    pub twist: TorsionState,
    /// The kinematics and the mass matrix's factors at the state the last step ended at,
    /// for the next output evaluation ([`StateCache`]; not serialized).
    #[serde(skip)]
    pub state_cache: StateCache,
}

/// A state vector ([`NI`] entries, more than serde's arrays) as a sequence of numbers; a
/// sequence of another length is refused, naming the lengths.
mod state_vector {
    use super::{VecI, NI};
    use serde::{Deserialize, Deserializer, Serializer};
    pub fn serialize<S: Serializer>(x: &VecI, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(x.iter())
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<VecI, D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        v.as_slice().try_into().map_err(|_| serde::de::Error::custom(format!("a state vector of the inline crank train has {NI} entries ({} given)", v.len())))
    }
}

/// `self.method::<K>(args)` with `K` the coordinates the engine integrates: all [`NI`]
/// with the coupled torsion, the first [`NI_BE`] with floating big ends, the first
/// [`NI_BENT`] with the crankshaft's bending and ideal big ends, otherwise (the rigid
/// engine) the first [`rigid_coordinates`] of 2, 4 or [`MAX_CYLINDERS`] cylinders, the
/// least that holds the engine's (the one place that choice is made).
macro_rules! over_its_coordinates {
    ($self:ident . $method:ident ( $($arg:expr),* )) => {
        if $self.body.twist.is_some() {
            $self.$method::<NI>($($arg),*)
        } else if !$self.engine.base.ideal_big_end {
            $self.$method::<NI_BE>($($arg),*)
        } else if $self.body.bending.is_some() {
            $self.$method::<NI_BENT>($($arg),*)
        } else if $self.engine.cylinders <= 2 {
            $self.$method::<{ rigid_coordinates(2) }>($($arg),*)
        } else if $self.engine.cylinders <= 4 {
            $self.$method::<{ rigid_coordinates(4) }>($($arg),*)
        } else {
            $self.$method::<NI_RIGID>($($arg),*)
        }
    };
}

/// What a step needs first, from an evaluation at its start state and inputs made already
/// ([`InlineTrain::outputs_and_step_start`]).
#[derive(Clone, Debug, PartialEq)]
pub struct StepStart {
    /// The torsion's forcing.
    forcing: Vec<f64>,
    /// The accelerations (0 on locked coordinates).
    acc: VecI,
    /// The work groups' powers (the quadratures' stage 0).
    power: [f64; NW],
    /// The interface kinematics the step's linearisation is taken about (they depend on the
    /// state alone, not on the inputs).
    about: LinearisationPoint,
}

/// The interface kinematics at one state that a linearisation is taken about
/// ([`InlineTrain::set_linearisation`]): per main bearing the journal's `[x, y]` and rates,
/// per cylinder the skirt edges' `[e_top, e_bot]` and rates and the big end's rod-frame
/// eccentricity and rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearisationPoint {
    mb: [([f64; 2], [f64; 2]); MAX_BEARINGS],
    skirt: [([f64; 2], [f64; 2]); MAX_CYLINDERS],
    be: [([f64; 2], [f64; 2]); MAX_CYLINDERS],
}

impl LinearisationPoint {
    fn of<const K: usize>(e: &Inline, kin: &Kin<K>) -> LinearisationPoint {
        let value_and_rate = |x: &[JetK<K>; 2]| ([x[0].v, x[1].v], [x[0].d, x[1].d]);
        let mut at = LinearisationPoint { mb: [([0.0; 2], [0.0; 2]); MAX_BEARINGS], skirt: [([0.0; 2], [0.0; 2]); MAX_CYLINDERS], be: [([0.0; 2], [0.0; 2]); MAX_CYLINDERS] };
        for j in 0..e.bearings() {
            at.mb[j] = value_and_rate(&kin.journal[j]);
        }
        for c in 0..e.cylinders {
            let cy = &kin.cyl[c];
            at.skirt[c] = value_and_rate(&[cy.e_top, cy.e_bot]);
            at.be[c] = value_and_rate(&cy.big_end);
        }
        at
    }
}

/// The mechanics at one state with one set of inputs: the velocities, the kinematics,
/// the assembled equations, the mass matrix's LU factors, the accelerations and the
/// locked rows' reactions.
struct Mechanics<const K: usize> {
    v: VecK<K>,
    kin: Kin<K>,
    asm: Asm<K>,
    lu: Option<LuK<K>>,
    acc: VecK<K>,
    res: VecK<K>,
}

impl<const K: usize> Mechanics<K> {
    fn blank() -> Mechanics<K> {
        Mechanics { v: [0.0; K], kin: Kin::blank(), asm: Asm::blank(), lu: None, acc: [0.0; K], res: [0.0; K] }
    }
}

/// What the mechanics of the state the last step ended at have that depends on that state
/// alone: the kinematics and the mass matrix's LU factors, with the coordinates and
/// velocities (bits) they were computed at. The next output evaluation (the master reads
/// the outputs after setting the step end's new inputs: only the inputs changed) assembles
/// the forces of its inputs into the kept mechanics, with those kinematics and factors,
/// instead of computing them again, when the state is that one bit for bit; the inputs and
/// the linearisation enter only the assembly, made anew. The engine and the crank body are
/// not changed after [`InlineTrain::new`] (nothing changes them; another engine is another
/// train). The step itself evaluates into the kept mechanics (no 30 kB blanked and moved
/// per step; its evaluations overwrite them exactly as they fill blank ones).
///
/// A cache, never a result of its own: not serialized, emptied by a clone, equal to any
/// other (two trains at the same state compute the same outputs whatever their caches
/// hold). Behind a mutex taken with `try_lock` only, so that an output evaluation through
/// `&self` can assemble into it; when it is busy the evaluation is made afresh.
#[derive(Default)]
pub struct StateCache(std::sync::Mutex<Option<Box<dyn std::any::Any + Send>>>);

/// The kept part of [`StateCache`] for an engine integrated over `K` coordinates: the
/// mechanics at `q`, `v` (their kinematics and mass factors; the assembly, the
/// accelerations and the reactions those of the last inputs evaluated there).
struct StatePart<const K: usize> {
    q: VecK<K>,
    v: VecK<K>,
    at: Mechanics<K>,
}

impl StateCache {
    /// What is kept, taken out (for a step, which evaluates into it) if it is of this
    /// coordinate count; a blank one otherwise.
    fn take<const K: usize>(&mut self) -> Box<StatePart<K>> {
        let slot = self.0.get_mut().unwrap_or_else(|poisoned| poisoned.into_inner());
        match slot.take().map(|b| b.downcast::<StatePart<K>>()) {
            Some(Ok(part)) => part,
            _ => Box::new(StatePart { q: [0.0; K], v: [0.0; K], at: Mechanics::blank() }),
        }
    }

    /// Keep `part`, whose mechanics are those of its `q`, `v`.
    fn keep<const K: usize>(&mut self, part: Box<StatePart<K>>) {
        *self.0.get_mut().unwrap_or_else(|poisoned| poisoned.into_inner()) = Some(part);
    }

    /// `f` of the kept mechanics, if they are of exactly `q`, `v` (every bit) and of this
    /// coordinate count, after `evaluate` has assembled the new inputs into them; `None`
    /// (nothing called) otherwise.
    fn with_kept<const K: usize, R>(&self, q: &VecK<K>, v: &VecK<K>, evaluate: impl FnOnce(&mut Mechanics<K>) -> Result<(), String>, f: impl FnOnce(&Mechanics<K>) -> R) -> Option<Result<R, String>> {
        let mut slot = self.0.try_lock().ok()?;
        let part = slot.as_mut()?.downcast_mut::<StatePart<K>>()?;
        let same = |a: &VecK<K>, b: &VecK<K>| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        if !(same(&part.q, q) && same(&part.v, v)) {
            return None;
        }
        Some(evaluate(&mut part.at).map(|()| f(&part.at)))
    }

    /// Whether something is kept (for the tests: that the cache is used at all).
    pub fn holds(&self) -> bool {
        self.0.try_lock().map(|slot| slot.is_some()).unwrap_or(false)
    }

    /// Drop what is kept.
    pub fn clear(&mut self) {
        *self.0.get_mut().unwrap_or_else(|poisoned| poisoned.into_inner()) = None;
    }
}

impl Clone for StateCache {
    fn clone(&self) -> Self {
        StateCache::default()
    }
}

impl PartialEq for StateCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for StateCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // the same for a kept and an empty cache: a train's printout is its state
        f.write_str("StateCache")
    }
}

struct Sys<'a, const K: usize> {
    e: &'a Inline,
    body: &'a CrankBody,
    idx: [usize; K],
    n: usize,
    q0: VecK<K>,
    v0: VecK<K>,
    path: &'a InlinePath,
    lin: &'a InlineLin,
    power_last: [f64; NW],
    power_stage: [[f64; NW]; 3],
    work: [f64; NW],
    /// The last evaluation's kinematics and equations, overwritten by the next (no copies
    /// of them per Newton iteration; borrowed, so that the step's end is evaluated into
    /// them without moving them, a copy of some 14 kB).
    kin: &'a mut Kin<K>,
    asm: &'a mut Asm<K>,
}

impl<const K: usize> Sys<'_, K> {
    fn full(&self, tau: f64, qf: &VecK<K>, vf: &VecK<K>) -> (VecK<K>, VecK<K>) {
        let mut q = [0.0; K];
        let mut v = self.v0;
        for i in 0..K {
            q[i] = self.q0[i] + self.v0[i] * tau;
        }
        for r in 0..self.n {
            q[self.idx[r]] = qf[r];
            v[self.idx[r]] = vf[r];
        }
        (q, v)
    }
}

impl<const K: usize> MechSystem<K> for Sys<'_, K> {
    fn n(&self) -> usize {
        self.n
    }
    fn eval(&mut self, tau: f64, qf: &VecK<K>, vf: &VecK<K>, jacobian: bool, out: &mut EvalK<K>) -> Result<(), String> {
        let (q, v) = self.full(tau, qf, vf);
        kinematics_into(self.e, self.body, &q, &v, self.kin)?;
        assemble_into(self.e, self.body, self.kin, &v, &self.path.at(tau), self.lin, jacobian, self.asm);
        let a = &*self.asm;
        self.power_last = a.power;
        if self.e.base.prescribed_speed {
            let (_, res) = solve(&self.e.free(), &a)?;
            self.power_last[W_DRIVE] = res[TH] * v[TH];
        }
        if self.n == K {
            // every coordinate free (the index map the identity): the matrices whole
            for i in 0..K {
                out.f[i] = a.q[i] - a.h[i];
            }
            out.m = a.m;
            if jacobian {
                out.k = a.k;
                out.c = a.c;
            }
            return Ok(());
        }
        for r in 0..self.n {
            let i = self.idx[r];
            out.f[r] = a.q[i] - a.h[i];
            for c in 0..self.n {
                let j = self.idx[c];
                out.m[r][c] = a.m[i][j];
                if jacobian {
                    out.k[r][c] = a.k[i][j];
                    out.c[r][c] = a.c[i][j];
                }
            }
        }
        Ok(())
    }
    fn stage_done(&mut self, stage: usize) {
        self.power_stage[stage] = self.power_last;
    }
    fn step_accepted(&mut self, h: f64) {
        advance_quadratures(&mut self.work, &mut self.power_stage, h);
    }
    fn reuse_iteration_matrix(&self) -> bool {
        REUSE_ITERATION_MATRIX
    }
}

/// Whether the inline crank train's BDF2 stage starts Newton from the trapezoidal stage's
/// iteration matrix ([`MechSystem::reuse_iteration_matrix`]: one Jacobian assembly and one
/// LU fewer per internal step). Measured on the shipped inline-4 (docs/model.md section
/// 4.8): the whole run's bearing loads, films and energy balance move far below the unit's
/// and the scenario's tolerances.
pub const REUSE_ITERATION_MATRIX: bool = true;

impl InlineTrain {
    /// Initial state: `theta_initial`, `speed_initial`, journals centred, pistons centred.
    pub fn new(engine: Inline, tol: Tolerances) -> Result<InlineTrain, String> {
        engine.validate().map_err(|e| format!("parameter `{}` = {}: {}", e.parameter, e.value, e.reason))?;
        let body = CrankBody::of(&engine)?;
        let mut q = [0.0; NI];
        let mut v = [0.0; NI];
        q[TH] = engine.base.theta_initial;
        v[TH] = engine.base.speed_initial;
        kinematics::<NI>(&engine, &body, &q, &v)?;
        let torsion = engine.torsion_model()?;
        let twist = TorsionState::at_rest(torsion.n());
        Ok(InlineTrain { engine, body, q, v, integrator: TrBdf2::new(0.0), tol, lin: InlineLin::default(), work: [0.0; NW], torsion, twist, state_cache: StateCache::default() })
    }

    /// (The superposed torsion's; with the coupled torsion the twist has no forcing of its
    /// own and this is not used.)
    ///
    /// The torques that drive the twist at the current state with `loads` (the elastic
    /// part: the rigid-body share removed). On throw `c`: the torque of cylinder `c`'s
    /// rod and piston about the crank axis at the rigid motion (gas, friction, gravity
    /// and their inertia forces: the generalised force on `theta` of those bodies), half
    /// of each neighbouring main bearing's friction torque, less the segment's
    /// `J_segment theta''`; on the flywheel the load and drive torques less
    /// `J_flywheel theta''`; on the damper ring `-J_ring theta''`.
    pub fn torsion_forcing(&self, loads: &InlineLoads) -> Result<Vec<f64>, String> {
        over_its_coordinates!(self.torsion_forcing_k(loads))
    }

    fn torsion_forcing_k<const K: usize>(&self, loads: &InlineLoads) -> Result<Vec<f64>, String> {
        self.with_mechanics::<K, _>(loads, &self.lin, |at| self.torsion_forcing_at(at, loads))
    }

    /// The mechanics of the current state with `loads` and `lin` into `at`: what the
    /// torsion's forcing and the outputs read (one evaluation serves both at a step's end).
    /// With `state_part_in_at` the kinematics and the mass matrix's factors in `at` are
    /// those of the current state already ([`StateCache`]) and are not computed again.
    fn mechanics_into<const K: usize>(&self, loads: &InlineLoads, lin: &InlineLin, at: &mut Mechanics<K>, state_part_in_at: bool) -> Result<(), String> {
        let e = &self.engine;
        at.v = head::<K>(&self.v);
        if !state_part_in_at {
            kinematics_into(e, &self.body, &head::<K>(&self.q), &at.v, &mut at.kin)?;
        }
        assemble_into(e, &self.body, &at.kin, &at.v, loads, lin, false, &mut at.asm);
        if !state_part_in_at {
            at.lu = mass_lu(&e.free(), &at.asm)?;
        }
        (at.acc, at.res) = solve_factored(&e.free(), &at.asm, at.lu.as_ref());
        Ok(())
    }

    /// `f` of the mechanics of the current state with `loads` and `lin`: assembled into
    /// what [`StateCache`] keeps of the current state, if it keeps it, otherwise evaluated
    /// afresh (the same bits either way).
    fn with_mechanics<const K: usize, R>(&self, loads: &InlineLoads, lin: &InlineLin, f: impl FnOnce(&Mechanics<K>) -> R) -> Result<R, String> {
        let (q, v) = (head::<K>(&self.q), head::<K>(&self.v));
        let mut f = Some(f);
        if let Some(r) = self.state_cache.with_kept::<K, R>(&q, &v, |at| self.mechanics_into::<K>(loads, lin, at, true), |at| (f.take().expect("called once"))(at)) {
            return r;
        }
        let mut at = Mechanics::blank();
        self.mechanics_into::<K>(loads, lin, &mut at, false)?;
        Ok((f.take().expect("not called on the kept mechanics"))(&at))
    }

    /// [`InlineTrain::torsion_forcing`] from the mechanics `at` of the current state with `loads`.
    fn torsion_forcing_at<const K: usize>(&self, at: &Mechanics<K>, loads: &InlineLoads) -> Vec<f64> {
        let (e, p) = (&self.engine, &self.engine.base);
        let Mechanics { kin, asm, acc, res, .. } = at;
        let n = e.cylinders;
        let mut f = vec![0.0; self.torsion.n()];
        let th_dd = acc[TH];
        for c in 0..n {
            let cy = &kin.cyl[c];
            let l = &loads.cyl[c];
            let mut t = 0.0;
            for (mass, com) in [(p.conrod_mass, &cy.rod_com), (p.piston_mass, &cy.piston_com)] {
                t -= mass * (accel(&com[0], &acc) * com[0].g[TH] + (accel(&com[1], &acc) + p.gravity) * com[1].g[TH]);
            }
            for (inertia, a) in [(p.conrod_inertia, &cy.rod_angle), (p.piston_inertia, &cy.tilt)] {
                t -= inertia * accel(a, &acc) * a.g[TH];
            }
            t += (-l.f_gas + l.skirt_friction + l.ring_friction) * cy.pin[1].g[TH];
            let lat = asm.skirt_lateral[c];
            t += lat[0] * cy.e_top.g[TH] + lat[1] * cy.e_bot.g[TH];
            if !p.ideal_big_end {
                // the big-end film's share of the theta row (its force through the rod-frame
                // eccentricity, its torque through w3 - phi')
                let fb = asm.big_end_force[c];
                t += fb[0] * cy.big_end[0].g[TH] + fb[1] * cy.big_end[1].g[TH] + l.big_end[2] * cy.big_end_omega.g[TH];
            }
            f[c] = t - e.segment_polar_inertia() * th_dd;
        }
        for j in 0..e.bearings() {
            let tq = loads.mb[j][2];
            f[j.saturating_sub(1).min(n - 1)] += 0.5 * tq;
            f[j.min(n - 1)] += 0.5 * tq;
        }
        let fw = self.torsion.flywheel();
        f[fw] = -asm.load_torque + if p.prescribed_speed { res[TH] } else { 0.0 } - self.torsion.inertia[fw] * th_dd;
        for (k, fk) in f.iter_mut().enumerate().skip(fw + 1) {
            *fk = -self.torsion.inertia[k] * th_dd;
        }
        self.torsion.elastic_part(&f)
    }

    /// The linearisation for the coming step about the current kinematics.
    pub fn set_linearisation(&mut self, partials: &InlinePartials) -> Result<(), String> {
        let about = over_its_coordinates!(self.linearisation_point_k());
        self.set_linearisation_about(partials, &about?);
        Ok(())
    }

    /// [`InlineTrain::set_linearisation`] about the kinematics `start` was evaluated at
    /// (from [`InlineTrain::outputs_and_step_start`] at the current state: the kinematics
    /// depend on the state alone, so these are the current ones bit for bit, and the
    /// kinematic map is not evaluated again); `None` evaluates them.
    pub fn set_linearisation_from(&mut self, partials: &InlinePartials, start: Option<&StepStart>) -> Result<(), String> {
        match start {
            Some(s) => {
                self.set_linearisation_about(partials, &s.about);
                Ok(())
            }
            None => self.set_linearisation(partials),
        }
    }

    fn linearisation_point_k<const K: usize>(&self) -> Result<LinearisationPoint, String> {
        // values only, which do not depend on the coordinate count (a jet's value and rate
        // never read its gradient): the engine's own count, the cheapest
        let mut kin = Kin::<K>::blank();
        kinematics_into(&self.engine, &self.body, &head::<K>(&self.q), &head::<K>(&self.v), &mut kin)?;
        Ok(LinearisationPoint::of(&self.engine, &kin))
    }

    fn set_linearisation_about(&mut self, partials: &InlinePartials, about: &LinearisationPoint) {
        let nonzero = |rows: &[[f64; 4]]| rows.iter().flatten().any(|&x| x != 0.0);
        let mut lin = InlineLin::default();
        for j in 0..self.engine.bearings() {
            let d = &partials.mb[j];
            let (x_ref, v_ref) = about.mb[j];
            lin.mb[j] = nonzero(d).then(|| Linear2 { k: [[d[0][0], d[0][1]], [d[1][0], d[1][1]]], c: [[d[0][2], d[0][3]], [d[1][2], d[1][3]]], x_ref, v_ref });
        }
        for c in 0..self.engine.cylinders {
            let s = &partials.skirt[c];
            let (tt, ta, bt, ba) = (&s[0], &s[1], &s[2], &s[3]);
            let (x_ref, v_ref) = about.skirt[c];
            lin.skirt[c] = nonzero(s).then(|| Linear2 {
                k: [[ta[0] - tt[0], ta[1] - tt[1]], [ba[0] - bt[0], ba[1] - bt[1]]],
                c: [[ta[2] - tt[2], ta[3] - tt[3]], [ba[2] - bt[2], ba[3] - bt[3]]],
                x_ref,
                v_ref,
            });
            // the big end's block in the rod frame, about the rod-frame eccentricity (as the
            // single-cylinder model's; none with the ideal big end)
            let d = &partials.be[c];
            let (x_ref, v_ref) = about.be[c];
            lin.be[c] = (!self.engine.base.ideal_big_end && nonzero(d)).then(|| Linear2 { k: [[d[0][0], d[0][1]], [d[1][0], d[1][1]]], c: [[d[0][2], d[0][3]], [d[1][2], d[1][3]]], x_ref, v_ref });
        }
        self.lin = lin;
    }

    /// Advance by `big_h` with the inputs following `path`.
    pub fn step(&mut self, big_h: f64, path: &InlinePath) -> Result<(), StepError> {
        self.step_from(big_h, path, None).map(|_| ())
    }

    /// [`InlineTrain::step`], returning the outputs at the step's end with the inputs
    /// `path.at(big_h)` and the linearisation of the step (bit for bit
    /// [`InlineTrain::outputs`] then: the same evaluation, made once for the torsion's
    /// forcing at the end and the outputs), with what the step needs at its start
    /// already known (`start`: from [`InlineTrain::outputs_and_step_start`] at this state
    /// with the inputs `path.at(0.0)`; `None` computes it): the same bits, one evaluation
    /// fewer.
    pub fn step_from(&mut self, big_h: f64, path: &InlinePath, start: Option<StepStart>) -> Result<InlineOutputs, StepError> {
        over_its_coordinates!(self.step_k(big_h, path, start))
    }

    fn step_k<const K: usize>(&mut self, big_h: f64, path: &InlinePath, start: Option<StepStart>) -> Result<InlineOutputs, StepError> {
        let free = self.engine.free();
        let mut idx = [0usize; K];
        let mut n = 0;
        for i in 0..K {
            if free[i] {
                idx[n] = i;
                n += 1;
            }
        }
        let mut qf = [0.0; K];
        let mut vf = [0.0; K];
        for r in 0..n {
            qf[r] = self.q[idx[r]];
            vf[r] = self.v[idx[r]];
        }
        // the integrator's evaluations go into `end`'s kinematics and equations, and then
        // the step end's (kinematics_into and assemble_into overwrite an earlier result
        // exactly as they fill a blank one)
        let mut kept = self.state_cache.take::<K>();
        let end = &mut kept.at;
        let mut sys = Sys {
            e: &self.engine,
            body: &self.body,
            idx,
            n,
            q0: head(&self.q),
            v0: head(&self.v),
            path,
            lin: &self.lin,
            power_last: [0.0; NW],
            power_stage: [[0.0; NW]; 3],
            work: self.work,
            kin: &mut end.kin,
            asm: &mut end.asm,
        };
        let (f0, a0) = match start {
            Some(start) => {
                // the integrator's first evaluation, made already: its accelerations and
                // its powers (the quadratures' stage 0)
                sys.power_last = start.power;
                let mut a0 = [0.0; K];
                for r in 0..n {
                    a0[r] = start.acc[idx[r]];
                }
                (start.forcing, Some(a0))
            }
            None if self.body.twist.is_some() => (Vec::new(), None),
            None => (self.torsion_forcing_k::<K>(&path.at(0.0)).map_err(StepError::System)?, None),
        };
        self.integrator.advance_from(&mut sys, &mut qf, &mut vf, a0.as_ref(), big_h, &self.tol)?;
        if a0.is_some() {
            // counted where it was made, as the integrator would have counted it
            self.integrator.stats.evaluations += 1;
        }
        let (q, v) = sys.full(big_h, &qf, &vf);
        self.work = sys.work;
        self.q = widen(&q);
        self.v = widen(&v);
        let loads = path.at(big_h);
        self.mechanics_into::<K>(&loads, &self.lin, end, false).map_err(StepError::System)?;
        if self.body.twist.is_none() {
            let f1 = self.torsion_forcing_at(end, &loads);
            self.torsion.step(&mut self.twist, big_h, &f0, &f1).map_err(StepError::System)?;
        }
        let outputs = self.outputs_at(end);
        // the end state's mechanics, for the output evaluation that follows
        (kept.q, kept.v) = (head(&self.q), head(&self.v));
        self.state_cache.keep::<K>(kept);
        Ok(outputs)
    }

    /// With floating big ends: why the state is no longer a crank pin in a bearing, when a
    /// pin is farther than [`super::sim::BIG_END_ESCAPE`] from its eye centre (no big-end
    /// bearing connected to that cylinder, or one that cannot hold the load); `None` otherwise.
    pub fn big_end_escaped(&self) -> Option<String> {
        if self.engine.base.ideal_big_end {
            return None;
        }
        (0..self.engine.cylinders).find_map(|c| {
            let e = self.q[be(c, 0)].hypot(self.q[be(c, 1)]);
            (!(e <= super::sim::BIG_END_ESCAPE)).then(|| {
                format!(
                    "the crank pin of cylinder {} is {e:.3e} m from its big-end eye centre (more than {:e} m, far beyond any big-end clearance): with ideal_big_end = false a big-end bearing must be connected to be_fx_{0}, be_fy_{0}, be_torque_{0}",
                    c + 1,
                    super::sim::BIG_END_ESCAPE
                )
            })
        })
    }

    /// All outputs at the current state with the given inputs and linearisation.
    pub fn outputs(&self, loads: &InlineLoads, lin: &InlineLin) -> Result<InlineOutputs, String> {
        over_its_coordinates!(self.outputs_k(loads, lin))
    }

    /// [`InlineTrain::outputs`] with `loads`, and from the same evaluation what a step from
    /// here with the inputs `loads` at its start needs first ([`StepStart`]: the torsion's
    /// forcing, [`InlineTrain::torsion_forcing`], and the integrator's first evaluation).
    /// Neither depends on `lin` when `lin` is this state's linearisation or none: a
    /// linearised force is exactly 0 at the state it was linearised about (`x - x_ref =
    /// +0`), and adding it changes no sum, so the outputs a master reads before a step give
    /// the step's start bit for bit ([`InlineTrain::step_from`]).
    pub fn outputs_and_step_start(&self, loads: &InlineLoads, lin: &InlineLin) -> Result<(InlineOutputs, StepStart), String> {
        over_its_coordinates!(self.outputs_and_step_start_k(loads, lin))
    }

    fn outputs_and_step_start_k<const K: usize>(&self, loads: &InlineLoads, lin: &InlineLin) -> Result<(InlineOutputs, StepStart), String> {
        self.with_mechanics::<K, _>(loads, lin, |at| {
            let mut power = at.asm.power;
            if self.engine.base.prescribed_speed {
                power[W_DRIVE] = at.res[TH] * at.v[TH];
            }
            let forcing = if self.body.twist.is_some() { Vec::new() } else { self.torsion_forcing_at(at, loads) };
            let start = StepStart { forcing, acc: widen(&at.acc), power, about: LinearisationPoint::of(&self.engine, &at.kin) };
            (self.outputs_at(at), start)
        })
    }

    fn outputs_k<const K: usize>(&self, loads: &InlineLoads, lin: &InlineLin) -> Result<InlineOutputs, String> {
        self.with_mechanics::<K, _>(loads, lin, |at| self.outputs_at(at))
    }

    /// [`InlineTrain::outputs`] from the mechanics `at` of the current state.
    fn outputs_at<const K: usize>(&self, at: &Mechanics<K>) -> InlineOutputs {
        let (e, p) = (&self.engine, &self.engine.base);
        let Mechanics { v, kin, asm, acc, res, .. } = at;
        let mut o = InlineOutputs { theta: self.q[TH], omega: self.v[TH], load_torque: asm.load_torque, work: self.work, ..Default::default() };
        if p.prescribed_speed {
            o.drive_torque = res[TH];
        }
        for c in 0..e.cylinders {
            let cy = &kin.cyl[c];
            // the cylinder's own crank angle and speed: its throw's, with the coupled twist
            let (theta_c, omega_c) = match self.body.twist {
                None => (self.q[TH] - e.firing_angle(c), self.v[TH]),
                Some(_) => (self.q[TH] + self.q[tw(c)] - e.firing_angle(c), self.v[TH] + self.v[tw(c)]),
            };
            o.cyl[c] = CylOut {
                theta: theta_c,
                piston_y: cy.pin[1].v,
                piston_s: e.pin_y_tdc() - cy.pin[1].v,
                piston_v: cy.pin[1].d,
                piston_a: accel(&cy.pin[1], &acc),
                piston_a_kinematic: super::kinematics::piston_acceleration(p.crank_radius, p.conrod_length, p.crank_offset, theta_c, omega_c),
                e_top: cy.e_top.v,
                e_bot: cy.e_bot.v,
                de_top: cy.e_top.d,
                de_bot: cy.e_bot.d,
                tilt: cy.tilt.v,
                big_end: cy.big_end.map(|x| x.v),
                big_end_v: cy.big_end.map(|x| x.d),
                big_end_omega: cy.big_end_omega.w,
                big_end_force: asm.big_end_force[c],
            };
        }
        for j in 0..e.bearings() {
            o.mb[j] = [kin.journal[j][0].v, kin.journal[j][1].v];
            o.mb_v[j] = [kin.journal[j][0].d, kin.journal[j][1].d];
        }
        // shaking force and moment: the inertia forces of every body and their moments
        // about (0, 0, z_ref) on the nominal axis
        let z_ref = 0.5 * (e.bearing_z(0) + e.bearing_z(e.bearings() - 1));
        let mut f = [0.0; 2];
        let mut m = [0.0; 3];
        let mut point_mass = |mass: f64, r: [f64; 3], a: [f64; 3]| {
            let fi = [-mass * a[0], -mass * a[1], -mass * a[2]];
            f[0] += fi[0];
            f[1] += fi[1];
            let d = [r[0], r[1], r[2] - z_ref];
            m[0] += d[1] * fi[2] - d[2] * fi[1];
            m[1] += d[2] * fi[0] - d[0] * fi[2];
            m[2] += d[0] * fi[1] - d[1] * fi[0];
        };
        let cc = &kin.crank_com;
        point_mass(self.body.mass, [cc[0].v, cc[1].v, cc[2].v], [accel(&cc[0], &acc), accel(&cc[1], &acc), accel(&cc[2], &acc)]);
        let mut planar_iz = 0.0;
        for c in 0..e.cylinders {
            let cy = &kin.cyl[c];
            let z = e.throw_z(c);
            for (mass, com) in [(p.conrod_mass, &cy.rod_com), (p.piston_mass, &cy.piston_com)] {
                point_mass(mass, [com[0].v, com[1].v, z], [accel(&com[0], &acc), accel(&com[1], &acc), 0.0]);
            }
            planar_iz += p.conrod_inertia * accel(&cy.rod_angle, &acc) + p.piston_inertia * accel(&cy.tilt, &acc);
        }
        // the bent masses: their inertia forces at the deflected place less the rigid
        // body's share of them, counted above
        for bm in &kin.bent {
            let r = bm.rigid.map(|x| x.v);
            let ar = bm.rigid.map(|x| accel(&x, &acc));
            let (d, ad) = (bm.deflection.map(|x| x.v), bm.deflection.map(|x| accel(&x, &acc)));
            point_mass(bm.mass, [r[0] + d[0], r[1] + d[1], r[2]], [ar[0] + ad[0], ar[1] + ad[1], ar[2]]);
            point_mass(-bm.mass, r, ar);
        }
        // the crank body's rotational momentum rate R (I w' + w x I w)
        let body_rate = momentum_rate(&self.body.inertia, &kin.w, &acc);
        for a in 0..3 {
            let lr = kin.rot[a][0] * body_rate[0] + kin.rot[a][1] * body_rate[1] + kin.rot[a][2] * body_rate[2];
            m[a] -= lr;
        }
        // the tilting flywheel's, S R (I_f w_f' + w_f x I_f w_f)
        if let (Some(fi), [f0, f1, f2]) = (&self.body.flywheel_rotor, kin.flywheel_w.as_slice()) {
            let wf = [f0.w, f1.w, f2.w];
            let wfd = [f0, f1, f2].map(|r| r.bias + (0..K).map(|k| r.g[k] * acc[k]).sum::<f64>());
            let iw = [fi[0] * wf[0], fi[1] * wf[1], fi[2] * wf[2]];
            let gyro = [wf[1] * iw[2] - wf[2] * iw[1], wf[2] * iw[0] - wf[0] * iw[2], wf[0] * iw[1] - wf[1] * iw[0]];
            let rate = [0, 1, 2].map(|a| fi[a] * wfd[a] + gyro[a]);
            for a in 0..3 {
                m[a] -= (0..3).map(|b| kin.flywheel_rot[a][b] * rate[b]).sum::<f64>();
            }
        }
        m[2] -= planar_iz;
        if let Some(t) = &self.body.twist {
            // the coupled torsion's segments: their inertia forces and rotational momentum
            // rates, each with its own angular velocity; the ring's R (J wr' e_z + J wr w x e_z)
            for (ci, sg) in kin.seg.iter().enumerate() {
                let c3 = sg.com.map(|x| x.v);
                let a3 = sg.com.map(|x| accel(&x, &acc));
                let fi = a3.map(|a| -t.segment_mass * a);
                f[0] += fi[0];
                f[1] += fi[1];
                let d = [c3[0], c3[1], c3[2] - z_ref];
                m[0] += d[1] * fi[2] - d[2] * fi[1];
                m[1] += d[2] * fi[0] - d[0] * fi[2];
                m[2] += d[0] * fi[1] - d[1] * fi[0];
                let rate = momentum_rate(&t.segment_inertia[ci], &sg.w, &acc);
                for a in 0..3 {
                    m[a] -= sg.rot[a][0] * rate[0] + sg.rot[a][1] * rate[1] + sg.rot[a][2] * rate[2];
                }
            }
            if t.ring_inertia > 0.0 {
                let ring = ring_rate(kin, v);
                let (wr, wrd) = (ring.w, ring.bias + (0..K).map(|k| ring.g[k] * acc[k]).sum::<f64>());
                let w = kin.w.map(|r| r.w);
                let body_rate = [t.ring_inertia * wr * w[1], -t.ring_inertia * wr * w[0], t.ring_inertia * wrd];
                for a in 0..3 {
                    m[a] -= kin.rot[a][0] * body_rate[0] + kin.rot[a][1] * body_rate[1] + kin.rot[a][2] * body_rate[2];
                }
            }
        }
        o.shaking_force = f;
        o.shaking_moment = m;
        let mut t = 0.0;
        for i in 0..K {
            for j in 0..K {
                t += 0.5 * v[i] * asm.m[i][j] * v[j];
            }
        }
        o.kinetic_energy = t;
        let mut u = self.body.mass * cc[1].v;
        for c in 0..e.cylinders {
            u += p.conrod_mass * kin.cyl[c].rod_com[1].v + p.piston_mass * kin.cyl[c].piston_com[1].v;
        }
        if let Some(t) = &self.body.twist {
            for sg in &kin.seg {
                u += t.segment_mass * sg.com[1].v;
            }
        }
        o.potential_energy = p.gravity * u;
        if let Some(beam) = &self.body.bending {
            let lift: f64 = kin.bent.iter().map(|bm| bm.mass * bm.deflection[1].v).sum();
            o.bending_energy = beam.energy(&kin.deflection);
            if let Some(k) = beam.flywheel_slope() {
                o.flywheel_slope = kin.deflection[k];
            }
            o.potential_energy = p.gravity * (u + lift) + o.bending_energy;
        }
        if let Some(t) = &self.body.twist {
            // the coupled twist: its coordinates, measured from the flywheel (theta); its
            // energy the chain's strain energy (its kinetic energy is the bodies')
            for c in 0..e.cylinders {
                o.throw_twist[c] = self.q[tw(c)];
            }
            o.twist = o.throw_twist[0];
            o.twist_rate = self.v[tw(0)];
            if t.ring_inertia > 0.0 {
                o.damper_twist = self.q[TW_RING] - self.q[tw(0)];
            }
            o.torsion_energy = t.energy(&self.q);
            o.torsion_work = self.work[W_TORSION];
            o.potential_energy += o.torsion_energy;
            return o;
        }
        let (tw, fw) = (&self.twist, self.torsion.flywheel());
        for c in 0..e.cylinders {
            o.throw_twist[c] = tw.phi[c] - tw.phi[fw];
        }
        o.twist = o.throw_twist[0];
        o.twist_rate = tw.dphi[0] - tw.dphi[fw];
        if self.torsion.n() > fw + 1 {
            o.damper_twist = tw.phi[fw + 1] - tw.phi[0];
        }
        o.torsion_energy = self.torsion.energy(tw);
        o.torsion_work = tw.work;
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn i4() -> Inline {
        Inline::e6(4, &e6_data::inline::I4_THROWS_DEG, &e6_data::inline::I4_FIRING_ORDER)
    }

    /// Prescribed speed on ideal bearings and guides: the shaking force over one
    /// revolution, sampled at `n` crank angles.
    fn shaking_over_a_revolution(e: &Inline, n: usize) -> Vec<[f64; 2]> {
        let mut e = e.clone();
        e.base.prescribed_speed = true;
        e.base.ideal_bearings = true;
        e.base.ideal_piston_guide = true;
        e.base.gravity = 0.0;
        let tol = Tolerances { rtol: 1e-6, atol_q: 1e-10, atol_v: 1e-6, max_steps: 1000 };
        let mut t = InlineTrain::new(e, tol).unwrap();
        (0..n)
            .map(|k| {
                t.q[TH] = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                t.outputs(&InlineLoads::default(), &InlineLin::default()).unwrap().shaking_force
            })
            .collect()
    }

    /// Amplitude of harmonic `order` of a signal sampled evenly over one revolution.
    fn harmonic(x: &[f64], order: usize) -> f64 {
        let n = x.len() as f64;
        let (mut a, mut b) = (0.0, 0.0);
        for (k, v) in x.iter().enumerate() {
            let ph = 2.0 * std::f64::consts::PI * order as f64 * k as f64 / n;
            a += v * ph.cos();
            b += v * ph.sin();
        }
        2.0 * a.hypot(b) / n
    }

    #[test]
    fn flat_plane_i4_cancels_the_first_order_and_doubles_up_the_second() {
        // Independent values (textbook balance of the inline-4, e.g. Heywood sec. 2.2 /
        // Taylor vol. 2 ch. 8): the reciprocating mass m_rec = m_piston + m_rod a / L
        // gives per cylinder the first-order force m_rec r w^2 cos(theta) and the
        // second-order force m_rec r w^2 lambda cos(2 theta), lambda = r / L (the exact
        // slider crank's second harmonic is lambda (1 + lambda^2 / 4 + ...), 1.3 % more for
        // the E6's lambda = 0.23). On the flat-plane crank (0-180-180-0) the first orders
        // cancel and the second orders add: 4 m_rec r w^2 lambda.
        let e = i4();
        let p = &e.base;
        let w = p.speed_initial;
        let m_rec = p.piston_mass + p.conrod_mass * p.conrod_com_from_big_end / p.conrod_length;
        let lambda = p.crank_radius / p.conrod_length;
        let second = 4.0 * m_rec * p.crank_radius * w * w * lambda;
        let fy: Vec<f64> = shaking_over_a_revolution(&e, 360).iter().map(|f| f[1]).collect();
        let single = Inline::e6(1, &[0.0], &[1]);
        let fy1: Vec<f64> = shaking_over_a_revolution(&single, 360).iter().map(|f| f[1]).collect();
        let first1 = harmonic(&fy1, 1);
        // the single cylinder's first order by hand: reciprocating m_rec r, rotating rod
        // share m_rod (1 - a / L) r, the crankshaft's unbalance m_cs y_cs (counterweights,
        // -6.8 mm), all at w^2 (the exact slider crank has no other first harmonic):
        // (0.07384 + 0.06284 - 0.10178) kg m x 35,532 /s^2 = 1,240 N
        let rot = p.conrod_mass * (1.0 - p.conrod_com_from_big_end / p.conrod_length) * p.crank_radius;
        let hand1 = (m_rec * p.crank_radius + rot + p.crankshaft_mass * p.crankshaft_com[1]).abs() * w * w;
        assert!((first1 / hand1 - 1.0).abs() < 1e-9, "{first1} vs {hand1}");
        // measured: 1st order 4e-13 of four single cylinders (cancels to round-off; the
        // issue asks below 2 %)
        let h1 = harmonic(&fy, 1);
        assert!(h1 < 1e-11 * 4.0 * first1, "first order {h1} N against 4 x {first1} N");
        // measured: 2nd order 1.33 % above 4 m_rec r w^2 lambda (2,401 N at 1800 rpm); the
        // lambda^2 / 4 term accounts for 1.32 %: bound 4 % (3x)
        let h2 = harmonic(&fy, 2);
        assert!((h2 / second - 1.0).abs() < 0.04, "second order {h2} N against {second} N");
        assert!((second - 2400.0).abs() < 50.0, "{second}");
        // and with the lambda^2 / 4 correction of the exact slider crank to 0.1 %
        let exact2 = second * (1.0 + lambda * lambda / 4.0);
        assert!((h2 / exact2 - 1.0).abs() < 1e-3, "second order {h2} N against {exact2} N");
    }

    #[test]
    fn one_cylinder_is_the_single_cylinder_model() {
        // independent value: the single-cylinder model of physics::model (its own tests
        // check it against the slider crank and the statics) at the same state gives the
        // same mass matrix on the shared coordinates, to round-off
        use super::super::model as m1;
        let e = Inline::e6(1, &[0.0], &[1]);
        let body = CrankBody::of(&e).unwrap();
        let mut q = [0.0; NI];
        let mut v = [0.0; NI];
        q[TH] = 0.7;
        v[TH] = 188.0;
        q[X0] = 3e-6;
        q[Y0] = -2e-6;
        q[xp(0)] = 5e-6;
        q[gp(0)] = 1e-4;
        v[xp(0)] = 1e-3;
        v[AX] = 1e-3;
        let kin = kinematics(&e, &body, &q, &v).unwrap();
        let a = assemble(&e, &body, &kin, &v, &InlineLoads::default(), &InlineLin::default(), false);
        let mut p1 = Params::e6();
        p1.mb2_z = p1.mb1_z + e.spacing;
        let mut q1 = [0.0; super::super::jet::N];
        let mut v1 = [0.0; super::super::jet::N];
        for (i1, i) in [(m1::TH, TH), (m1::X0, X0), (m1::Y0, Y0), (m1::AX, AX), (m1::AY, AY), (m1::XP, xp(0)), (m1::GP, gp(0))] {
            q1[i1] = q[i];
            v1[i1] = v[i];
        }
        let k1 = m1::kinematics(&p1, &q1, &v1).unwrap();
        let a1 = m1::assemble(&p1, &k1, &v1, &m1::Loads::default(), &m1::Linearisation::default());
        let map = [TH, X0, Y0, AX, AY, xp(0), gp(0)];
        for r in 0..7 {
            assert!((a.h[map[r]] - a1.h[r]).abs() <= 1e-9 * (1.0 + a1.h[r].abs()), "h[{r}] {} {}", a.h[map[r]], a1.h[r]);
            assert!((a.q[map[r]] - a1.q[r]).abs() <= 1e-9 * (1.0 + a1.q[r].abs()), "q[{r}]");
            for c in 0..7 {
                assert!((a.m[map[r]][map[c]] - a1.m[r][c]).abs() <= 1e-12 * (1.0 + a1.m[r][c].abs()), "m[{r}][{c}] {} {}", a.m[map[r]][map[c]], a1.m[r][c]);
            }
        }
    }

    /// Energy drift `|T + U - sum work - (T0 + U0)|` over 100 steps of 0.1 ms, relative to
    /// `T0`, at the internal tolerance `rtol` (pistons on ideal guides, a constant gas
    /// force on cylinder 1 doing work): the rigid crank on ideal bearings, or with
    /// `films` on undamped linear films of 2e8 N/m (whose work is `work_mb`), and then
    /// with `bending` the crank bending on them.
    fn energy_drift(rtol: f64, films: bool, bending: bool) -> f64 {
        let mut e = i4();
        e.base.ideal_bearings = !films;
        e.base.ideal_piston_guide = true;
        e.bending = bending.then(crate::physics::crank_beam::BendingData::e6);
        let tol = Tolerances { rtol, atol_q: rtol * 1e-4, atol_v: rtol, max_steps: 1_000_000 };
        let mut t = InlineTrain::new(e, tol).unwrap();
        if films {
            t.lin.mb = [Some(Linear2::spring(2e8, 0.0)); MAX_BEARINGS];
        }
        let mut loads = [0.0; N_INPUTS];
        loads[0] = 5e3;
        let path = InlinePath::held(loads);
        let l = path.at(0.0);
        let o0 = t.outputs(&l, &InlineLin::default()).unwrap();
        for _ in 0..100 {
            t.step(1e-4, &path).unwrap();
        }
        let o1 = t.outputs(&l, &InlineLin::default()).unwrap();
        assert!(o1.work[W_GAS].abs() > 1.0, "{:?}", o1.work);
        let e0 = o0.kinetic_energy + o0.potential_energy;
        let e1 = o1.kinetic_energy + o1.potential_energy - o1.work.iter().sum::<f64>();
        (e1 - e0).abs() / o0.kinetic_energy
    }

    #[test]
    fn energy_balance_closes_and_converges_with_the_tolerance() {
        // conservation law: T + U - sum(work) is constant; the integrator's error is the
        // only departure, so it must fall with the tolerance (TR-BDF2, error per unit step
        // controlled to rtol)
        let coarse = energy_drift(1e-8, false, false);
        let fine = energy_drift(1e-10, false, false);
        // measured: 3.58e-7 at rtol 1e-8, 4.05e-8 at rtol 1e-10 (8.8 times less): bounds 3x
        assert!(coarse < 1.1e-6, "{coarse:e}");
        assert!(fine < 1.2e-7, "{fine:e}");
        assert!(fine < coarse / 3.0, "{fine:e} vs {coarse:e}");
    }

    #[test]
    fn with_bending_the_energy_balance_closes_as_tightly_as_for_the_rigid_crank() {
        // conservation law, as above, on films: the strain energy is in U, so T + U - sum(work)
        // stays constant to the integrator's error with the crank bending as without
        let rigid = energy_drift(1e-8, true, false);
        let bent = energy_drift(1e-8, true, true);
        eprintln!("energy drift on films at rtol 1e-8: rigid {rigid:e}, bending {bent:e}");
        // measured: rigid 1.03e-9, bending 1.62e-11 (of T0 over 10 ms): bounds 3x each
        assert!(rigid < 3.1e-9 && bent < 4.9e-11, "{bent:e} vs {rigid:e}");
    }

    #[test]
    fn throws_that_do_not_fit_the_firing_order_are_refused() {
        let e = Inline::e6(4, &[0.0, 180.0, 0.0, 180.0], &[1, 3, 4, 2]);
        let err = e.validate().unwrap_err();
        assert_eq!(err.parameter, "throw_angle_3");
        let e = Inline::e6(4, &[0.0, 180.0, 180.0, 0.0], &[1, 3, 3, 2]);
        assert_eq!(e.validate().unwrap_err().parameter, "firing_order");
        assert!(i4().validate().is_ok());
    }
}

#[cfg(test)]
mod torsion_tests {
    use super::*;

    fn i4() -> Inline {
        Inline::e6(4, &e6_data::inline::I4_THROWS_DEG, &e6_data::inline::I4_FIRING_ORDER)
    }

    /// Holzer's table (Den Hartog, Mechanical Vibrations, sec. 5.5; Ker Wilson vol. 1):
    /// the residual torque beyond the last inertia of a free-free chain swinging at `w`
    /// with amplitude 1 at the first; its zeros are the natural frequencies.
    fn holzer_residual(j: &[f64], k: &[f64], w: f64) -> f64 {
        let (mut theta, mut torque) = (1.0, 0.0);
        for i in 0..j.len() {
            torque += j[i] * w * w * theta;
            if i < k.len() {
                theta -= torque / k[i];
            }
        }
        torque
    }

    /// Roots of the Holzer residual up to `w_max` by bisection on a fine scan (also the
    /// coupled twist's tests').
    pub(super) fn holzer_frequencies(j: &[f64], k: &[f64], w_max: f64) -> Vec<f64> {
        let mut roots = Vec::new();
        let n = 20_000;
        let mut prev = (1e-3, holzer_residual(j, k, 1e-3));
        for i in 1..=n {
            let w = w_max * i as f64 / n as f64;
            let r = holzer_residual(j, k, w);
            if r.signum() != prev.1.signum() {
                let (mut a, mut b) = (prev.0, w);
                for _ in 0..200 {
                    let m = 0.5 * (a + b);
                    if holzer_residual(j, k, m).signum() == holzer_residual(j, k, a).signum() {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                roots.push(0.5 * (a + b));
            }
            prev = (w, r);
        }
        roots
    }

    #[test]
    fn the_i4_torsional_modes_are_holzers_and_the_first_is_near_the_hand_estimate() {
        let e = i4();
        let t = e.torsion_model().unwrap();
        // the chain by hand from the E6 data (e6_data::inline::torsion, Tables 5.2, 5.3, 5.6):
        // G = 205 GPa / 2.58 = 79.46 GPa, J = pi 0.06^4 / 32 = 1.272e-6 m^4, G J = 1.011e5 N m^2;
        // Carter's length of one throw: (52 + 0.8 x 26) + 0.75 x 36 x (60 / 50)^4
        // + 1.5 x 55.56 x 60^4 / (26 x 70^3) = 72.8 + 56.0 + 121.1 = 249.9 mm, so
        // k = 4.045e5 N m/rad; to the flywheel G J / (125.0 + 110) mm = 4.30e5 N m/rad.
        // Throw inertia 0.030071 + 14.96 x 6.80e-3^2 (segment) + 2.01 x 0.563 x r^2 (rod,
        // rotating) + 1.329 x r^2 / 2 (reciprocating mean) = 0.03561 kg m^2; flywheel 2.4546.
        let k_hand = 79.46e9 * std::f64::consts::PI * 0.06f64.powi(4) / 32.0 / 0.2499;
        let kf_hand = 79.46e9 * std::f64::consts::PI * 0.06f64.powi(4) / 32.0 / (0.12495 + 0.110);
        let springs: Vec<f64> = (0..t.n() - 1).map(|i| -t.k[i][i + 1]).collect();
        for (i, s) in springs.iter().enumerate() {
            let hand = if i < 3 { k_hand } else { kf_hand };
            assert!((s / hand - 1.0).abs() < 1e-3, "spring {i}: {s} vs {hand}");
        }
        assert!((t.inertia[0] - 0.03561).abs() < 1e-5 && t.inertia[4] == 2.454628, "{:?}", t.inertia);
        // the natural frequencies against the Holzer table of the same chain
        let holzer = holzer_frequencies(&t.inertia, &springs, 1.2 * t.omega[3]);
        assert_eq!(holzer.len(), 4, "{holzer:?}");
        for (m, h) in t.omega.iter().zip(&holzer) {
            assert!((m / h - 1.0).abs() < 1e-9, "{m} vs Holzer {h}");
        }
        // Hand estimate of the first mode (two inertias): the four throws (0.1425 kg m^2)
        // lumped midway between throws 2 and 3, 1 / (1 / 4.30e5 + 1.5 / 4.045e5) = 1.658e5
        // N m/rad from the flywheel: w^2 = k (J1 + J2) / (J1 J2) = 1.231e6 /s^2, 176.6 Hz.
        // The lumping puts all the throws' inertia at mid-length, so it lies low; measured
        // 193.5 Hz (+9.6 %): the issue's 10 %. Plausible: an inline-4 of this bore with a car's
        // flywheel runs its first mode at several hundred hertz; the E6's research flywheel
        // (2.45 kg m^2, ten times a car's) and the 140 mm throw pitch bring it down.
        let f1 = t.omega[0] / (2.0 * std::f64::consts::PI);
        assert!((f1 / 176.6 - 1.0).abs() < 0.10, "{f1} Hz");
    }

    #[test]
    fn the_damper_scenario_takes_e6_datas_ring_and_its_mass_ratio_is_a_tuned_dampers() {
        // the one home of the ring's inertia is e6_data; the scenario's number is its copy
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/i4_1800rpm_damper.toml")).unwrap();
        let line = text.lines().find(|l| l.starts_with("damper_inertia")).expect("damper_inertia in the damper scenario");
        let value: f64 = line.split('=').nth(1).unwrap().split('#').next().unwrap().trim().parse().unwrap();
        assert_eq!(value, e6_data::inline::damper::INERTIA);
        // mu = J_d / J_modal of the first mode at the front throw: by hand (Holzer
        // amplitudes 1, 0.870, 0.627, 0.302, -0.041 of the chain above) J_modal = 0.03561
        // (1 + 0.757 + 0.393 + 0.091) + 2.4546 x 0.00165 = 0.0838 kg m^2, mu = 0.117
        let (j_modal, _) = i4().torsion_model().unwrap().modal_inertia_at(0, 0);
        assert!((j_modal - 0.0838).abs() < 2e-4, "{j_modal}");
        let mu = value / j_modal;
        assert!((mu - 0.117).abs() < 2e-3, "{mu}");
    }

    /// The inline-4 on ideal bearings and guides, no gravity, with `edit` applied.
    fn train(edit: impl Fn(&mut Inline)) -> InlineTrain {
        let mut e = i4();
        e.base.ideal_bearings = true;
        e.base.ideal_piston_guide = true;
        e.base.gravity = 0.0;
        e.base.load = super::super::table::LoadTorque::Constant(0.0);
        edit(&mut e);
        let tol = Tolerances { rtol: 1e-8, atol_q: 1e-12, atol_v: 1e-8, max_steps: 1_000_000 };
        InlineTrain::new(e, tol).unwrap()
    }

    #[test]
    fn a_steady_torque_on_the_front_throw_twists_the_shaft_by_its_compliance() {
        // statics: crank held at 90 deg (prescribed speed 0), a gas force F on cylinder 1:
        // the slider crank's torque F r (sin + lambda sin cos / sqrt(..)) = F r at 90 deg
        // (zero offset) enters at the front throw, the drive takes it at the flywheel, and
        // the twist settles at F r (3 / k + 1 / k_f), k, k_f by hand as in the test above
        let mut t = train(|e| {
            e.base.prescribed_speed = true;
            e.base.speed_initial = 0.0;
            e.base.theta_initial = std::f64::consts::FRAC_PI_2;
            e.torsion.damping_ratio = 0.5;
        });
        let f = 5e3;
        let mut loads = [0.0; N_INPUTS];
        loads[0] = f;
        let path = InlinePath::held(loads);
        for _ in 0..200 {
            t.step(1e-4, &path).unwrap();
        }
        let o = t.outputs(&path.at(0.0), &InlineLin::default()).unwrap();
        let gj = 79.46e9 * std::f64::consts::PI * 0.06f64.powi(4) / 32.0;
        let hand = f * e6_data::engine::CRANK_RADIUS * (3.0 * 0.2499 + 0.12495 + 0.110) / gj;
        // measured: 5.4e-5 relative (the hand figures' rounding): bound 1.6e-4
        assert!((o.twist / hand - 1.0).abs() < 1.6e-4, "{} vs {hand}", o.twist);
        // and each throw's twist falls towards the flywheel by F r / k per throw
        // (measured: 5.3e-5)
        assert!((o.throw_twist[1] / (hand - f * e6_data::engine::CRANK_RADIUS * 0.2499 / gj) - 1.0).abs() < 1.6e-4);
    }

    #[test]
    fn without_damping_the_twists_energy_is_the_work_of_the_throws_torques() {
        // conservation law: with damping zero and no load, the torsional energy changes by
        // the work of its forcing only (a free-running inline-4, a constant gas force on
        // cylinder 1, the inertia torques of all four); with damping, less
        let run = |zeta: f64| {
            let mut t = train(|e| e.torsion.damping_ratio = zeta);
            let mut loads = [0.0; N_INPUTS];
            loads[0] = 5e3;
            let path = InlinePath::held(loads);
            let mut peak: f64 = 0.0;
            for _ in 0..200 {
                t.step(1e-4, &path).unwrap();
                peak = peak.max(t.outputs(&path.at(0.0), &InlineLin::default()).unwrap().twist.abs());
            }
            let o = t.outputs(&path.at(0.0), &InlineLin::default()).unwrap();
            (o.torsion_energy, o.torsion_work, peak)
        };
        let (e, w, peak) = run(0.0);
        // measured: peak twist 3.9e-3 rad; E - W of W round-off: 1.2e-14 with the BDF2
        // stage's own iteration matrix, 6.5e-14 since it starts from the trapezoidal stage's
        // (REUSE_ITERATION_MATRIX moved the forcing's last bits): bound 2e-13
        assert!(peak > 1e-3, "{peak}");
        assert!(((e - w) / w).abs() < 2e-13, "{e} vs {w}");
        let (e, w, _) = run(0.05);
        assert!(e < w, "{e} vs {w}");
    }
}

#[cfg(test)]
mod bending_tests {
    use super::*;
    use crate::physics::crank_beam::BendingData;

    fn i4() -> Inline {
        Inline::e6(4, &e6_data::inline::I4_THROWS_DEG, &e6_data::inline::I4_FIRING_ORDER)
    }

    /// The E6 inline-4 held at `theta = 0` (prescribed speed 0), pistons on ideal guides,
    /// each journal on a stiff linear film `k_film` N/m with a dashpot that settles it,
    /// the mean gas force on every piston, bending on or off; stepped until static.
    /// Returns the vertical bearing reactions on the journals, N (+: upwards).
    fn static_reactions(bending: bool, k_film: f64) -> [f64; 5] {
        let mut e = i4();
        e.base.prescribed_speed = true;
        e.base.speed_initial = 0.0;
        e.base.theta_initial = 0.0;
        e.base.ideal_piston_guide = true;
        e.bending = bending.then(BendingData::e6);
        let tol = Tolerances { rtol: 1e-8, atol_q: 1e-14, atol_v: 1e-10, max_steps: 1_000_000 };
        let mut t = InlineTrain::new(e, tol).unwrap();
        // dashpot: twice critical for the lightest coordinate (a few kg on k_film)
        let film = Linear2::spring(k_film, 4.0 * (k_film * 5.0).sqrt());
        t.lin.mb = [Some(film); MAX_BEARINGS];
        let mut loads = [0.0; N_INPUTS];
        for c in 0..4 {
            // the shipped run's mean gas force, 7,778 N over four cylinders
            loads[7 * c] = 7778.0 / 4.0;
        }
        let path = InlinePath::held(loads);
        for _ in 0..200 {
            t.step(2e-4, &path).unwrap();
        }
        // the journals have settled on their dashpots; the flywheel on its overhang, with
        // no film of its own, still swings about its static deflection (with its tilt in
        // two modes of its own, undamped on films this stiff): the Hann-weighted mean over
        // the next 0.1 s, whose weights leave of a sinusoid's non-integer last period a
        // residue falling as the cube of the periods (a plain mean's falls as the periods),
        // is the static state
        let mut r = [0.0; 5];
        let n = 500;
        let hann = |i: usize| (std::f64::consts::PI * i as f64 / n as f64).sin().powi(2);
        let total: f64 = (0..=n).map(hann).sum();
        for i in 0..=n {
            let o = t.outputs(&path.at(0.0), &t.lin).unwrap();
            let weight = hann(i) / total;
            for j in 0..5 {
                r[j] -= weight * k_film * o.mb[j][1];
            }
            if i < n {
                t.step(2e-4, &path).unwrap();
            }
        }
        r
    }

    #[test]
    fn every_cylinder_count_bends_and_keeps_its_energy() {
        // one to six cylinders (firing in order, each throw at its firing angle), on
        // undamped linear films, a constant gas force on cylinder 1: the bending
        // coordinates are the N - 1 interior journals and the flywheel, and T + U - sum(work)
        // stays constant to the integrator's error (conservation law)
        for n in 1..=MAX_CYLINDERS {
            let mut e = super::big_end_tests::firing_in_order(n);
            e.bending = Some(BendingData::e6());
            let tol = Tolerances { rtol: 1e-8, atol_q: 1e-12, atol_v: 1e-8, max_steps: 1_000_000 };
            let mut t = InlineTrain::new(e, tol).unwrap();
            // the interior journals, the flywheel's deflection and its slope
            assert_eq!(t.body.bending.as_ref().unwrap().coordinates(), n + 1);
            t.lin.mb = [Some(Linear2::spring(2e8, 0.0)); MAX_BEARINGS];
            let (drift, o1) = super::big_end_tests::held_gas_force_energy_drift(&mut t);
            eprintln!("{n} cylinders: energy drift {drift:e}, strain energy {:e} J, flywheel slope {:?} rad", o1.bending_energy, o1.flywheel_slope);
            // measured with the tilt (the flywheel's slope at 1e-4 rad, swinging at 1800
            // rpm, so its gyroscopic and convective terms at work): 9.1e-11 at most (one
            // cylinder; 1.7e-12 to 6.0e-11 for the others; without the tilt 2.5e-10 at most):
            // bound 7.5e-10, as before
            assert!(drift < 7.5e-10 && o1.bending_energy > 0.0, "{n} cylinders: {drift:e}");
            assert!(o1.flywheel_slope[0].hypot(o1.flywheel_slope[1]) > 1e-7, "{n} cylinders: the flywheel did not tilt ({:?})", o1.flywheel_slope);
        }
    }

    #[test]
    fn the_bending_coordinates_carry_the_condensed_mass() {
        // Independent value: with every throw at TDC or BDC (theta = 0) a vertical
        // deflection of a pin moves its rod and piston with it, as rigid bodies (the rod's
        // angle depends on the lateral distance only), so the vertical bending coordinates'
        // mass is sum m T^T T with m = segment + rod + piston (14.96 + 2.01 + 0.45 kg) at each
        // pin, the flywheel's 85.23 kg on its deflection and, with the tilt, its diametral
        // inertia J_d = 1.32959 kg m^2 (Table 5.2) on its slope: at rest and untilted the
        // flywheel's body-frame angular velocity along its diameters is the slopes' rates
        // (-dy/dz', dx/dz'), so its kinetic energy J_d (dx/dz'^2 + dy/dz'^2) / 2. The condensed
        // mass by the formulas of BeamCoupling::condensed_mass and TiltCoupling::condensed_mass
        // (the beam's transfer, not the jets), against the mass matrix the jets assemble.
        // With floating big ends the same: at a fixed eccentricity the rod's eye moves with
        // its pin (E = B - e), so the rod and piston still ride on the bending
        use crate::physics::crank_beam::{BeamCoupling, FlywheelInertia, TiltCoupling, MAX_TILT};
        for tilt in [true, false] {
            for ideal_big_end in [true, false] {
                let mut e = i4();
                e.bending = Some(BendingData { flywheel_tilt: tilt, ..BendingData::e6() });
                e.base.ideal_big_end = ideal_big_end;
                let body = CrankBody::of(&e).unwrap();
                let q = [0.0; NI];
                let v = [0.0; NI];
                let kin = kinematics(&e, &body, &q, &v).unwrap();
                let a = assemble(&e, &body, &kin, &v, &InlineLoads::default(), &InlineLin::default(), false);
                let beam = body.bending.as_ref().unwrap();
                let beam_of_e = e.beam(&BendingData::e6()).unwrap();
                let throw = 14.96 + 2.01 + 0.45;
                let hand: [[f64; MAX_TILT]; MAX_TILT] = if tilt {
                    TiltCoupling::of(&beam_of_e).unwrap().condensed_mass(throw, &FlywheelInertia { mass: 85.23, diametral: 1.32959, polar: 2.454628 })
                } else {
                    let m = BeamCoupling::of(&beam_of_e).unwrap().condensed_mass(throw, 85.23);
                    std::array::from_fn(|k| std::array::from_fn(|l| if k < MAX_BENDING && l < MAX_BENDING { m[k][l] } else { 0.0 }))
                };
                assert_eq!(beam.coordinates(), if tilt { 5 } else { 4 });
                for k in 0..beam.coordinates() {
                    for l in 0..beam.coordinates() {
                        let m = a.m[coordinate_index(beam, k, 1)][coordinate_index(beam, l, 1)];
                        // measured: 4.2e-16 of the diagonal at most (round-off), both kinds of
                        // big end, with and without the tilt: bound 1.3e-15
                        assert!((m - hand[k][l]).abs() <= 1.3e-15 * hand[k][k].abs(), "tilt {tilt}, ideal big end {ideal_big_end}: M[{k}][{l}] {m} against {}", hand[k][l]);
                    }
                    assert!(a.m[coordinate_index(beam, k, 1)][coordinate_index(beam, k, 1)] > 1.0, "coordinate {k} massless");
                }
                if tilt {
                    // the slope's own mass is the diametral inertia in both planes (the X
                    // plane's pins carry less of the rods and pistons, but the slope moves
                    // the pins little): J_d plus the pins' share sum m T_s^2
                    let s = beam.flywheel_slope().unwrap();
                    let pins: f64 = (0..4).map(|c| throw * beam.pin(c)[s].powi(2)).sum();
                    eprintln!("slope mass {} (Y), {} (X): J_d 1.32959 + pins' {pins:e}", a.m[slope(1)][slope(1)], a.m[slope(0)][slope(0)]);
                    assert!((a.m[slope(1)][slope(1)] - 1.32959 - pins).abs() < 1e-14);
                }
            }
        }
    }

    #[test]
    fn on_stiff_films_the_bending_crank_shares_its_loads_as_the_continuous_beam() {
        // Independent values: the continuous beam's reactions by the generalised
        // three-moment (Clapeyron) equation for the E6 inline-4's sections with each
        // throw's weight (segment, rod, piston: 17.42 kg x 9.81) and mean gas force
        // (7,778 N / 4) at its pin and the flywheel's weight on its overhang, written by
        // the force method in crank_beam.rs's tests (which the beam matches to 2.8e-5):
        // 661, 2,594, 2,134, 1,571, 2,338 N (docs/model.md section 4.10). Films of 1e12 N/m,
        // 500 times the beam's span stiffness, stand for rigid supports.
        let clapeyron = [661.0, 2594.0, 2134.0, 1571.0, 2338.0];
        let bent = static_reactions(true, 1e12);
        eprintln!("bending on stiff films: {bent:?}");
        for j in 0..5 {
            // measured with the tilt: 7.3e-4 at most (bearing 1; 661.5 / 2,593.9 / 2,133.9 /
            // 1,570.9 / 2,337.5 N: the quoted reactions rounded to the newton, the films' yield
            // and what the flywheel's swing leaves in the Hann mean; without the tilt and a
            // plain mean 9.2e-4): bound 1.2e-3
            assert!((bent[j] / clapeyron[j] - 1.0).abs() < 1.2e-3, "bearing {}: {} N against Clapeyron's {} N", j + 1, bent[j], clapeyron[j]);
        }
        // Independent value for the rigid crank on the same films: a rigid shaft on equal
        // springs deflects linearly, so its reactions a + b z_j are fixed by the force and
        // moment balance alone (the same loads at z = 0, 0.14, 0.28, 0.42 m, the flywheel
        // at 0.60 m; bearings at -0.07 + 0.14 j)
        let rigid = static_reactions(false, 1e12);
        eprintln!("rigid on stiff films: {rigid:?}");
        let g = e6_data::engine::GRAVITY;
        let throw = (14.96 + 2.01 + 0.45) * g + 7778.0 / 4.0;
        let zl = [(0.0, throw), (0.14, throw), (0.28, throw), (0.42, throw), (0.60, 85.23 * g)];
        let (f, m): (f64, f64) = (zl.iter().map(|l| l.1).sum(), zl.iter().map(|l| l.1 * l.0).sum());
        let zs: Vec<f64> = (0..5).map(|j| -0.07 + 0.14 * j as f64).collect();
        let (s0, s1, s2) = (5.0, zs.iter().sum::<f64>(), zs.iter().map(|z| z * z).sum::<f64>());
        let det = s0 * s2 - s1 * s1;
        let (a, b) = ((f * s2 - m * s1) / det, (s0 * m - s1 * f) / det);
        for j in 0..5 {
            let hand = a + b * zs[j];
            // measured: 1.0e-14 at most (round-off): bound 3e-14
            assert!((rigid[j] / hand - 1.0).abs() < 3e-14, "rigid bearing {}: {} N against {hand} N", j + 1, rigid[j]);
        }
    }
}

#[cfg(test)]
mod bending_dynamics_tests {
    use super::*;
    use crate::physics::crank_beam::{BendingData, Condensed};

    #[test]
    fn over_a_revolution_the_bending_crank_keeps_the_beams_statics_on_average() {
        // Conservation law: over a periodic motion every mass's mean acceleration is zero,
        // and the bending coordinates' generalised inertia forces are the transfer T times
        // the masses' Y accelerations (constant coefficients), so the cycle means obey the
        // beam's statics exactly: K_r w = T^T f + R, with w the journals' mean Y
        // positions, f the pins' and flywheel's static loads (weights and the constant gas
        // forces) and R the films' mean forces. The inline-4 at a prescribed 1800 rpm, the
        // pistons on ideal guides, each journal on a linear film (2e8 N/m, 2e5 N s/m), a
        // constant gas force on each piston; settled over twenty revolutions, then one
        // revolution's means by the trapezoidal rule (spectrally exact for a periodic
        // signal). The flywheel on its overhang has no film of its own and is damped only
        // through the journals: with its tilt its backward whirl (some 80 Hz) is damped
        // little by 5e4 N s/m (twenty revolutions leave 1.9e-5 of bearing 2's mean, eighty
        // 2.4e-9), by 2e5 N s/m enough for twenty.
        // With the tilt the premise holds to second order only: the flywheel's angular
        // velocity has terms of second order in its slopes (the rotation S R, e.g. the spin
        // component's dx/dz' dy/dz), whose means over a whirl are not zero (a circular whirl's
        // dx/dz' dy/dz has the mean -A^2 Omega / 2); that floor is some 1e-8 at the bearing
        // next to the flywheel (1.55e-8 with 1e6 N s/m, 1.4e-8 with 2e5).
        let mut e = Inline::e6(4, &e6_data::inline::I4_THROWS_DEG, &e6_data::inline::I4_FIRING_ORDER);
        e.base.prescribed_speed = true;
        e.base.ideal_piston_guide = true;
        e.bending = Some(BendingData::e6());
        let w = e.base.speed_initial;
        let tol = Tolerances { rtol: 1e-8, atol_q: 1e-14, atol_v: 1e-10, max_steps: 1_000_000 };
        let mut t = InlineTrain::new(e.clone(), tol).unwrap();
        let (k, c) = (2e8, 2e5);
        t.lin.mb = [Some(Linear2::spring(k, c)); MAX_BEARINGS];
        let f_gas = 7778.0 / 4.0;
        let mut loads = [0.0; N_INPUTS];
        for cyl in 0..4 {
            loads[7 * cyl] = f_gas;
        }
        let path = InlinePath::held(loads);
        let n = 720;
        let h = 2.0 * std::f64::consts::PI / w / n as f64;
        for _ in 0..20 * n {
            t.step(h, &path).unwrap();
        }
        let sample = |t: &InlineTrain| {
            let o = t.outputs(&path.at(0.0), &t.lin).unwrap();
            [0, 1, 2, 3, 4].map(|j| (o.mb[j][1], -k * o.mb[j][1] - c * o.mb_v[j][1]))
        };
        let mut sums = [(0.0, 0.0); 5];
        let mut add = |s: [(f64, f64); 5], weight: f64| {
            for j in 0..5 {
                sums[j].0 += weight * s[j].0 / n as f64;
                sums[j].1 += weight * s[j].1 / n as f64;
            }
        };
        add(sample(&t), 0.5);
        for i in 0..n {
            t.step(h, &path).unwrap();
            add(sample(&t), if i + 1 == n { 0.5 } else { 1.0 });
        }
        let beam = e.beam(&BendingData::e6()).unwrap();
        let Condensed { stiffness: kr, transfer: tr } = beam.condensed().unwrap();
        let g = e.base.gravity;
        let p = &e.base;
        let mut f: Vec<(usize, f64)> = beam.pin_node.iter().map(|&i| (i, -f_gas - (p.crankshaft_mass + p.conrod_mass + p.piston_mass) * g)).collect();
        f.push((beam.flywheel_node, -p.flywheel_mass * g));
        for j in 1..4 {
            let elastic: f64 = (0..5).map(|l| kr[j][l] * sums[l].0).sum();
            let loads: f64 = f.iter().map(|&(node, x)| tr[node][j] * x).sum();
            let statics = elastic - loads;
            eprintln!("bearing {}: mean film force {} N, beam statics {statics} N", j + 1, sums[j].1);
            // measured with the tilt: 1.6e-9, 3.2e-9, 1.4e-8 (the second-order floor above, what
            // is left of the start's transient and the integrator's error; without the tilt
            // 8.5e-10, 2.1e-10, 2.4e-9 with 5e4 N s/m): bound 4.5e-8
            assert!((sums[j].1 / statics - 1.0).abs() < 4.5e-8, "bearing {}: {} N against {statics} N", j + 1, sums[j].1);
        }
    }
}

#[cfg(test)]
mod big_end_tests {
    use super::*;

    #[test]
    fn one_cylinder_with_a_floating_big_end_is_the_single_cylinder_model() {
        // independent value: the single-cylinder model of physics::model with its floating
        // big end (its own tests, units/crank_train/tests/big_end.rs, check the rod-frame
        // kinematics against the slider crank by hand and the film force that keeps the pin
        // centred against the kineto-statics), at the same state and inputs: the mass
        // matrix, velocity terms, generalised forces (with every input nonzero, the big
        // end's film force, torque and linearisation among them), the work-group powers and
        // the big-end bearing's kinematics, to round-off
        use super::super::model as m1;
        let mut e = Inline::e6(1, &[0.0], &[1]);
        e.base.ideal_big_end = false;
        let body = CrankBody::of(&e).unwrap();
        let mut q = [0.0; NI];
        let mut v = [0.0; NI];
        let state = [(TH, 0.7, 188.0), (X0, 3e-6, 2e-4), (Y0, -2e-6, -1e-4), (AX, 1e-5, 1e-3), (AY, -2e-5, 5e-4), (xp(0), 5e-6, 1e-3), (gp(0), 1e-4, 2e-2), (be(0, 0), 1.2e-5, 3e-3), (be(0, 1), -2.1e-5, -4e-3)];
        for (i, x, xd) in state {
            q[i] = x;
            v[i] = xd;
        }
        let kin = kinematics(&e, &body, &q, &v).unwrap();
        let mut loads = InlineLoads::default();
        loads.cyl[0] = CylLoads { f_gas: 9e3, skirt: [120.0, 40.0, 80.0, 30.0], skirt_friction: 4.0, ring_friction: -15.0, big_end: [310.0, -7400.0, -0.6] };
        loads.mb[0] = [150.0, 3e3, -0.4];
        loads.mb[1] = [-90.0, 4e3, -0.3];
        let be_film = Linear2 { k: [[-3e8, 2e7], [-1e7, -4e8]], c: [[-2e4, 0.0], [0.0, -3e4]], x_ref: [1e-5, -2e-5], v_ref: [2e-3, -3e-3] };
        let lin = InlineLin { be: [Some(be_film); MAX_CYLINDERS], ..Default::default() };
        let a = assemble(&e, &body, &kin, &v, &loads, &lin, true);
        let mut p1 = Params::e6();
        p1.mb2_z = p1.mb1_z + e.spacing;
        p1.ideal_big_end = false;
        let mut q1 = [0.0; super::super::jet::N];
        let mut v1 = [0.0; super::super::jet::N];
        let map = [(m1::TH, TH), (m1::X0, X0), (m1::Y0, Y0), (m1::AX, AX), (m1::AY, AY), (m1::XP, xp(0)), (m1::GP, gp(0)), (m1::BX, be(0, 0)), (m1::BY, be(0, 1))];
        for (i1, i) in map {
            q1[i1] = q[i];
            v1[i1] = v[i];
        }
        let k1 = m1::kinematics(&p1, &q1, &v1).unwrap();
        let l1 = m1::Loads { f_gas: 9e3, mb1_fx: 150.0, mb1_fy: 3e3, mb1_torque: -0.4, mb2_fx: -90.0, mb2_fy: 4e3, mb2_torque: -0.3, skirt_f_tt: 120.0, skirt_f_ta: 40.0, skirt_f_bt: 80.0, skirt_f_ba: 30.0, skirt_friction: 4.0, ring_friction: -15.0, be_fx: 310.0, be_fy: -7400.0, be_torque: -0.6 };
        let a1 = m1::assemble_with(&p1, &k1, &v1, &l1, &m1::Linearisation { be: Some(be_film), ..Default::default() }, true);
        let close = |x: f64, y: f64, tol: f64| (x - y).abs() <= tol * (1.0 + y.abs());
        let worst = |f: &dyn Fn(usize, usize, usize, usize) -> (f64, f64)| {
            let mut w: f64 = 0.0;
            for &(r1, r) in &map {
                for &(c1, c) in &map {
                    let (x, y) = f(r, c, r1, c1);
                    w = w.max((x - y).abs() / (1.0 + y.abs()));
                }
            }
            w
        };
        eprintln!(
            "largest differences (relative to 1 + |single-cylinder value|): M {:e}, K {:e}, C {:e}, h {:e}, Q {:e}",
            worst(&|r, c, r1, c1| (a.m[r][c], a1.m[r1][c1])),
            worst(&|r, c, r1, c1| (a.k[r][c], a1.k[r1][c1])),
            worst(&|r, c, r1, c1| (a.c[r][c], a1.c[r1][c1])),
            worst(&|r, _, r1, _| (a.h[r], a1.h[r1])),
            worst(&|r, _, r1, _| (a.q[r], a1.q[r1])),
        );
        for &(r1, r) in &map {
            // measured: M 3.3e-16, h 2.3e-14, Q 7.0e-16, K and C 0 (round-off; the one
            // crank body of the inline model sums its parts in another order): bounds 1e-15,
            // 7e-14, 2.1e-15, and 1e-15 for K and C
            assert!(close(a.h[r], a1.h[r1], 7e-14), "h[{r1}] {} {}", a.h[r], a1.h[r1]);
            assert!(close(a.q[r], a1.q[r1], 2.1e-15), "Q[{r1}] {} {}", a.q[r], a1.q[r1]);
            for &(c1, c) in &map {
                assert!(close(a.m[r][c], a1.m[r1][c1], 1e-15), "M[{r1}][{c1}] {} {}", a.m[r][c], a1.m[r1][c1]);
                assert!(close(a.k[r][c], a1.k[r1][c1], 1e-15), "K[{r1}][{c1}] {} {}", a.k[r][c], a1.k[r1][c1]);
                assert!(close(a.c[r][c], a1.c[r1][c1], 1e-15), "C[{r1}][{c1}] {} {}", a.c[r][c], a1.c[r1][c1]);
            }
        }
        // the big end's share of the power (the single cylinder's work_be) and its kinematics
        // (measured: equal to the bit, the same helpers on the same jets: bounds 1e-15)
        assert!(close(a.power[W_BE], a1.power[m1::W_BE], 1e-15) && a1.power[m1::W_BE].abs() > 1e-3, "{} {}", a.power[W_BE], a1.power[m1::W_BE]);
        let cy = &kin.cyl[0];
        for axis in 0..2 {
            assert!(close(cy.big_end[axis].v, k1.big_end[axis].v, 1e-15) && close(cy.big_end[axis].d, k1.big_end[axis].d, 1e-15), "be axis {axis}");
            assert!(close(a.big_end_force[0][axis], a1.big_end_force[axis], 1e-15));
        }
        assert!(close(cy.big_end_omega.w, k1.big_end_omega.w, 1e-15), "{} {}", cy.big_end_omega.w, k1.big_end_omega.w);
        assert!(k1.big_end[0].v.abs() > 1e-6 && k1.big_end[1].v.abs() > 1e-6);
    }

    /// `n` cylinders firing in order (each throw at its firing angle) on undamped linear
    /// main films (2e8 N/m) and undamped linear big-end films (`k_be` N/m, rod frame),
    /// pistons on ideal guides, a constant gas force on cylinder 1: the energy drift
    /// `|T + U - sum work - (T0 + U0)| / T0` over 50 steps of 0.1 ms, and the work of the
    /// big-end films (J).
    fn big_end_energy_drift(n: usize, k_be: f64) -> (f64, f64) {
        let mut e = firing_in_order(n);
        e.base.ideal_big_end = false;
        let tol = Tolerances { rtol: 1e-8, atol_q: 1e-12, atol_v: 1e-8, max_steps: 1_000_000 };
        let mut t = InlineTrain::new(e, tol).unwrap();
        t.lin.mb = [Some(Linear2::spring(2e8, 0.0)); MAX_BEARINGS];
        t.lin.be = [Some(Linear2::spring(k_be, 0.0)); MAX_CYLINDERS];
        let (drift, o1) = held_gas_force_energy_drift(&mut t);
        (drift, o1.work[W_BE])
    }

    #[test]
    fn floating_big_ends_on_a_bending_crank_keep_its_energy() {
        // conservation law, as above, with both kinds of extra coordinates at once: the
        // crankshaft's bending (the interior journals and the flywheel) and each cylinder's
        // floating big end, on undamped linear main films (2e8 N/m) and big-end films
        // (2e8 N/m), one to six cylinders: T + U - sum(work) constant to the integrator's
        // error, the beam storing strain energy and the big-end films doing work
        for n in 1..=MAX_CYLINDERS {
            let mut e = super::big_end_tests::firing_in_order(n);
            e.base.ideal_big_end = false;
            e.bending = Some(BendingData::e6());
            let tol = Tolerances { rtol: 1e-8, atol_q: 1e-12, atol_v: 1e-8, max_steps: 1_000_000 };
            let mut t = InlineTrain::new(e, tol).unwrap();
            // the interior journals, the flywheel's deflection and its slope
            assert_eq!(t.body.bending.as_ref().unwrap().coordinates(), n + 1);
            t.lin.mb = [Some(Linear2::spring(2e8, 0.0)); MAX_BEARINGS];
            t.lin.be = [Some(Linear2::spring(2e8, 0.0)); MAX_CYLINDERS];
            let (drift, o1) = held_gas_force_energy_drift(&mut t);
            let pin = o1.cyl[0].big_end;
            eprintln!("{n} cylinders, bending and floating big ends: energy drift {drift:e}, strain energy {:e} J, big-end work {:e} J, pin {pin:?}", o1.bending_energy, o1.work[W_BE]);
            // measured with the tilt: 7.0e-11 at most (five cylinders; 1.5e-11 to 4.5e-11 for
            // the others; without the tilt 7.7e-11), the beam storing 6.8e-3 to 0.10 J and the
            // big-end films 0.04 to 0.22 J: bound 2.3e-10, as before
            assert!(drift < 2.3e-10 && o1.bending_energy > 0.0 && o1.work[W_BE] < -1e-3, "{n} cylinders: {drift:e}");
            assert!(o1.flywheel_slope[0].hypot(o1.flywheel_slope[1]) > 1e-7, "{n} cylinders: the flywheel did not tilt ({:?})", o1.flywheel_slope);
        }
    }

    /// The E6 inline engine of `n` cylinders firing in order, each throw at its firing
    /// angle (`720 k / n` deg), its pistons on ideal guides.
    pub(super) fn firing_in_order(n: usize) -> Inline {
        let order: Vec<usize> = (1..=n).collect();
        let throws: Vec<f64> = (0..n).map(|k| (k as f64 * 720.0 / n as f64).rem_euclid(360.0)).collect();
        let mut e = Inline::e6(n, &throws, &order);
        e.base.ideal_piston_guide = true;
        e
    }

    /// `t` driven by a gas force of 5 kN on cylinder 1 held constant (every other
    /// input 0) over 50 steps of 0.1 ms: the energy drift `|T + U - sum work - (T0 +
    /// U0)| / T0` and the outputs at the end.
    pub(super) fn held_gas_force_energy_drift(t: &mut InlineTrain) -> (f64, InlineOutputs) {
        let mut loads = [0.0; N_INPUTS];
        loads[0] = 5e3;
        let path = InlinePath::held(loads);
        let o0 = t.outputs(&path.at(0.0), &t.lin).unwrap();
        for _ in 0..50 {
            t.step(1e-4, &path).unwrap();
        }
        let o1 = t.outputs(&path.at(0.0), &t.lin).unwrap();
        let drift = (o1.kinetic_energy + o1.potential_energy - o1.work.iter().sum::<f64>() - o0.kinetic_energy - o0.potential_energy).abs() / o0.kinetic_energy;
        (drift, o1)
    }

    #[test]
    fn every_cylinder_count_with_floating_big_ends_keeps_its_energy() {
        // conservation law: on undamped films T + U - sum(work) is constant (the films' work
        // is work_mb and work_be, the negative of their strain energy), to the integrator's
        // error, for one to six cylinders
        for n in 1..=MAX_CYLINDERS {
            let (drift, w_be) = big_end_energy_drift(n, 2e8);
            eprintln!("{n} cylinders, floating big ends: energy drift {drift:e}, big-end film work {w_be:e} J");
            // measured: 6.8e-11 at most (one cylinder; 9.5e-12 to 3.5e-11 for the others),
            // the big-end films storing 0.02 to 0.15 J: bound 2.1e-10
            assert!(drift < 2.1e-10 && w_be < -1e-3, "{n} cylinders: {drift:e}, {w_be:e}");
        }
    }
}

/// The hot path's shortcuts (written in place, sparse sums, one evaluation for two uses)
/// against the plain computations they replace, bit for bit: a shortcut that changed a
/// single bit would change the shipped runs' results.
#[cfg(test)]
mod in_place_tests {
    use super::*;
    use crate::physics::crank_beam::BendingData;

    /// The i4 on films (bearings, skirts) and its variants: rigid, bending, floating big ends.
    fn engines() -> Vec<Inline> {
        let rigid = Inline::e6(4, &e6_data::inline::I4_THROWS_DEG, &e6_data::inline::I4_FIRING_ORDER);
        let mut bent = rigid.clone();
        bent.bending = Some(BendingData { youngs_modulus: e6_data::inline::bending::YOUNGS_MODULUS, web_depth: e6_data::inline::bending::WEB_DEPTH, flywheel_tilt: true });
        let mut floating = rigid.clone();
        floating.base.ideal_big_end = false;
        vec![rigid, bent, floating]
    }

    /// A state off the centre in every coordinate (so that no gradient is trivially 0).
    fn state(k: f64) -> (VecI, VecI) {
        let (mut q, mut v) = ([0.0; NI], [0.0; NI]);
        for i in 0..NI {
            q[i] = k * 1e-6 * (1.0 + 0.37 * i as f64).sin();
            v[i] = k * 1e-3 * (0.5 + 0.21 * i as f64).cos();
        }
        q[TH] = 0.7 * k;
        v[TH] = 188.5;
        (q, v)
    }

    /// Every input held at `50 cos(phase + 0.7 i)`.
    fn held_inputs(phase: f64) -> InlinePath {
        let mut a = [0.0; N_INPUTS];
        for (i, x) in a.iter_mut().enumerate() {
            *x = 50.0 * (phase + 0.7 * i as f64).cos();
        }
        InlinePath::held(a)
    }

    /// Every input nonzero, and a linearisation on every bearing, skirt and big end.
    fn loads_and_partials() -> (InlineLoads, InlinePartials) {
        let mut a = [0.0; N_INPUTS];
        for (i, x) in a.iter_mut().enumerate() {
            *x = 100.0 * (1.0 + 0.3 * i as f64).sin();
        }
        let mut p = InlinePartials::default();
        let d = |s: f64| [[-2e8 * s, 3e6, -1e4, 20.0], [-4e6, -1.5e8 * s, 15.0, -2e4]];
        p.mb = [0, 1, 2, 3, 4, 5, 6].map(|j| d(1.0 + 0.1 * j as f64));
        p.be = [0, 1, 2, 3, 4, 5].map(|c| d(0.5 + 0.1 * c as f64));
        p.skirt = [0, 1, 2, 3, 4, 5].map(|c| [0, 1, 2, 3].map(|f| [-1e7, 2e6, -3e3, 50.0].map(|x| x * (1.0 + 0.05 * (c * 4 + f) as f64))));
        (InlineLoads::from_array(&a), p)
    }

    fn bits<T: std::fmt::Debug>(x: &T) -> String {
        // Debug prints every f64 so that it reads back to the same bits, -0.0 as -0.0
        format!("{x:?}")
    }

    #[test]
    fn sin_cos_is_the_jets_sine_and_cosine() {
        // independent value: JetK::sin and JetK::cos
        for x in [-7.3, -0.2, 0.0, 1e-9, 2.1, 1e4] {
            let j = JetK::<NI>::coord(3, x, 0.37 * x - 1.0);
            assert_eq!(bits(&sin_cos(j)), bits(&(j.sin(), j.cos())));
        }
    }

    #[test]
    fn outer_terms_is_the_plain_sum_of_outer_products_bit_for_bit() {
        // independent value: the textbook triple loop m_ij += s_t a_t,i b_t,j over every
        // entry and every term in order, zeros included. A large term, a small one and
        // most of the large one taken back make the order of the terms visible in the
        // last bits (summed in another order, some entries differ).
        let vec = |seed: f64| {
            let mut x = [0.0; 9];
            for (i, xi) in x.iter_mut().enumerate() {
                if (i as f64 * seed).sin() > -0.3 {
                    *xi = (seed * (i + 1) as f64).cos() * 10f64.powi((i as i32 * 3) % 17 - 8);
                }
            }
            x
        };
        let (a, b, c) = (vec(1.3), vec(2.9), vec(0.7));
        let vecs = [&a, &b, &c];
        let terms = [(1.0, 0, 1), (1e-13, 2, 0), (-0.7, 0, 1), (0.0, 0, 0), (3.1, 1, 2)];
        let mut m = [[0.0; 9]; 9];
        m[2][3] = 5.5;
        let mut plain = m;
        for (s, x, y) in terms {
            for i in 0..9 {
                for j in 0..9 {
                    plain[i][j] += s * vecs[x][i] * vecs[y][j];
                }
            }
        }
        outer_sum(&mut m, vecs, terms);
        assert_eq!(bits(&m), bits(&plain));
        let mut single = [[0.0; 9]; 9];
        let mut plain = single;
        outer(&mut single, -2.5, &c, &b);
        for i in 0..9 {
            for j in 0..9 {
                plain[i][j] += -2.5 * c[i] * b[j];
            }
        }
        assert_eq!(bits(&single), bits(&plain));
    }

    #[test]
    fn kinematics_and_equations_written_over_an_earlier_result_are_the_fresh_ones() {
        // independent value: kinematics and assemble into fresh (blank) storage; the
        // in-place versions write over the result of another state (with Newton's k and c)
        let (loads, partials) = loads_and_partials();
        for e in engines() {
            let body = CrankBody::of(&e).unwrap();
            let mut t = InlineTrain::new(e.clone(), Tolerances { rtol: 1e-4, atol_q: 1e-9, atol_v: 1e-6, max_steps: 1000 }).unwrap();
            (t.q, t.v) = state(1.0);
            t.set_linearisation(&partials).unwrap();
            let (q1, v1) = state(1.0);
            let (q2, v2) = state(-2.0);
            let mut kin = Kin::<NI>::blank();
            let mut asm = Asm::<NI>::blank();
            kinematics_into(&e, &body, &q2, &v2, &mut kin).unwrap();
            assemble_into(&e, &body, &kin, &v2, &loads, &t.lin, true, &mut asm);
            kinematics_into(&e, &body, &q1, &v1, &mut kin).unwrap();
            let fresh = kinematics(&e, &body, &q1, &v1).unwrap();
            assert_eq!(bits(&kin), bits(&fresh), "bending {:?} ideal big end {}", e.bending.is_some(), e.base.ideal_big_end);
            for jac in [true, false] {
                assemble_into(&e, &body, &kin, &v1, &loads, &t.lin, jac, &mut asm);
                let fresh = assemble(&e, &body, &fresh, &v1, &loads, &t.lin, jac);
                if jac {
                    assert_eq!(bits(&asm), bits(&fresh));
                } else {
                    // without jac, k and c are left as they were (nothing reads them)
                    assert_eq!(bits(&(asm.m, asm.h, asm.q, asm.power, asm.skirt_lateral, asm.journal_linear, asm.big_end_force, asm.load_torque)), bits(&(fresh.m, fresh.h, fresh.q, fresh.power, fresh.skirt_lateral, fresh.journal_linear, fresh.big_end_force, fresh.load_torque)));
                }
            }
        }
    }

    #[test]
    fn a_step_with_its_outputs_and_the_start_forcing_of_the_outputs_are_the_plain_calls() {
        // independent value: step, then outputs with the step's end inputs and
        // linearisation, as the unit did before; the forcing at the start with the step's
        // linearisation (torsion_forcing) against the one from the outputs read before the
        // linearisation was set (outputs_and_forcing with none)
        let (loads, partials) = loads_and_partials();
        for e in engines() {
            let mut t = InlineTrain::new(e, Tolerances { rtol: 1e-4, atol_q: 1e-9, atol_v: 1e-6, max_steps: 1000 }).unwrap();
            (t.q, t.v) = state(0.3);
            let mut path = held_inputs(0.4);
            for (i, d) in path.derivatives.iter_mut().enumerate() {
                *d = [1e4 * (i as f64).sin(), 1e7 * (i as f64).cos(), 0.0];
            }
            let (_, before) = t.outputs_and_step_start(&path.at(0.0), &InlineLin::default()).unwrap();
            let mut about_start = t.clone();
            t.set_linearisation(&partials).unwrap();
            assert!(t.lin.mb[0].is_some() && t.lin.skirt[3].is_some());
            // the linearisation about the start's kinematics is the one about the state's
            about_start.set_linearisation_from(&partials, Some(&before)).unwrap();
            assert_eq!(bits(&about_start.lin), bits(&t.lin));
            let forcing = t.torsion_forcing(&path.at(0.0)).unwrap();
            assert_eq!(bits(&before.forcing), bits(&forcing));
            let (mut plain, mut shortcut, mut cached) = (t.clone(), t.clone(), t.clone());
            plain.step(2e-5, &path).unwrap();
            let o_plain = plain.outputs(&path.at(2e-5), &plain.lin).unwrap();
            let o_short = shortcut.step_from(2e-5, &path, None).unwrap();
            let o_cached = cached.step_from(2e-5, &path, Some(before)).unwrap();
            assert_eq!(bits(&o_short), bits(&o_plain));
            assert_eq!(bits(&o_cached), bits(&o_plain));
            assert_eq!(bits(&shortcut), bits(&plain));
            assert_eq!(bits(&cached), bits(&plain));
            let _ = loads;
        }
    }

    #[test]
    fn the_output_evaluation_after_a_step_takes_the_end_states_kinematics_bit_for_bit() {
        // independent value: the same evaluation on a clone of the stepped train (a clone
        // keeps nothing: its kinematics and mass factors are computed anew). After a step,
        // with other inputs than the step end's (the master's new ones) and with the step's
        // linearisation or none, for the rigid, the bent and the floating engine; then with
        // the velocities moved (the coordinates kept) and with the coordinates moved (the
        // velocities kept), where what is kept must not be used.
        let (_, partials) = loads_and_partials();
        for e in engines() {
            let mut t = InlineTrain::new(e, Tolerances { rtol: 1e-4, atol_q: 1e-9, atol_v: 1e-6, max_steps: 1000 }).unwrap();
            (t.q, t.v) = state(0.3);
            let inputs = held_inputs;
            t.set_linearisation(&partials).unwrap();
            assert!(!t.state_cache.holds());
            t.step_from(2e-5, &inputs(0.4), None).unwrap();
            assert!(t.state_cache.holds(), "the step keeps its end state's kinematics");
            let read = |t: &InlineTrain| {
                let new = inputs(1.9).at(0.0);
                (bits(&t.outputs_and_step_start(&new, &InlineLin::default()).unwrap()), bits(&t.outputs(&new, &t.lin).unwrap()))
            };
            let fresh = t.clone();
            assert!(!fresh.state_cache.holds());
            assert_eq!(read(&t), read(&fresh));
            let (q0, v0) = (t.q, t.v);
            t.v[TH] += 3.0;
            t.v[X0] += 1e-3;
            assert_eq!(read(&t), read(&t.clone()), "velocities moved");
            t.v = v0;
            t.q[X0] += 2e-6;
            t.q[TH] += 0.01;
            assert_eq!(read(&t), read(&t.clone()), "coordinates moved");
            t.q = q0;
            assert_eq!(read(&t), read(&fresh), "back at the kept state");
        }
    }

    /// `t` stepped over `K` coordinates (the first `K` of the [`NI`]).
    fn stepped_over<const K: usize>(t: &InlineTrain, path: &InlinePath) -> (InlineOutputs, InlineTrain) {
        let mut t = t.clone();
        let o = t.step_k::<K>(2e-5, path, None).unwrap();
        (o, t)
    }

    #[test]
    fn the_rigid_engine_over_its_own_coordinates_is_the_engine_over_seventeen_bit_for_bit() {
        // independent value: the same engine integrated over the 17 coordinates of six
        // cylinders (NI_RIGID: what every rigid engine was integrated over before the count
        // was chosen by cylinders), the coordinates of the absent cylinders locked at 0.
        // The step, its outputs, the whole state after it and the output evaluation with
        // the step's start (the unit's GetReal) must be the same to the bit for 1, 2, 3, 4
        // and 6 cylinders (9, 9, 13, 13 and 17 coordinates).
        let (loads, partials) = loads_and_partials();
        for (n, throws, order) in [(1, &[0.0][..], &[1][..]), (2, &[0.0, 0.0], &[1, 2]), (3, &[0.0, 120.0, 240.0], &[1, 3, 2]), (4, &e6_data::inline::I4_THROWS_DEG[..], &e6_data::inline::I4_FIRING_ORDER[..]), (6, &[0.0, 120.0, 240.0, 240.0, 120.0, 0.0], &[1, 5, 3, 6, 2, 4])] {
            let e = Inline::e6(n, throws, order);
            let mut t = InlineTrain::new(e, Tolerances { rtol: 1e-4, atol_q: 1e-9, atol_v: 1e-6, max_steps: 1000 }).unwrap();
            let (mut q, mut v) = state(0.4);
            for i in rigid_coordinates(n)..NI {
                (q[i], v[i]) = (0.0, 0.0);
            }
            (t.q, t.v) = (q, v);
            t.set_linearisation(&partials).unwrap();
            let mut path = InlinePath::held(std::array::from_fn(|i| 80.0 * (0.3 + 0.9 * i as f64).sin()));
            path.derivatives[0] = [-3e6, 1e9, 0.0];
            let (o17, t17) = stepped_over::<NI_RIGID>(&t, &path);
            let mut own = t.clone();
            let o = own.step_from(2e-5, &path, None).unwrap();
            assert_eq!(bits(&o), bits(&o17), "{n} cylinders");
            assert_eq!(bits(&own), bits(&t17), "{n} cylinders");
            assert!(own.integrator.stats.evaluations > 1);
            let read = t.outputs_and_step_start(&loads, &InlineLin::default()).unwrap();
            let read17 = t.outputs_and_step_start_k::<NI_RIGID>(&loads, &InlineLin::default()).unwrap();
            assert_eq!(bits(&read), bits(&read17), "{n} cylinders");
        }
    }

    #[test]
    fn too_few_coordinates_for_the_cylinders_are_an_error_naming_the_count() {
        // an inline-4 needs its first 13 coordinates (5 + 2 x 4): over 9 the kinematic map
        // refuses, naming both counts, rather than read past the state
        let e = Inline::e6(4, &e6_data::inline::I4_THROWS_DEG, &e6_data::inline::I4_FIRING_ORDER);
        let body = CrankBody::of(&e).unwrap();
        let err = kinematics::<9>(&e, &body, &[0.0; 9], &[0.0; 9]).unwrap_err();
        assert!(err.contains("4 cylinders") && err.contains("first 13") && err.contains("9 given"), "{err}");
        assert!(kinematics::<13>(&e, &body, &[0.0; 13], &[0.0; 13]).is_ok());
    }

    #[test]
    fn rotated_is_the_single_cylinder_models_rotate_bit_for_bit() {
        // independent value: physics::model::rotate (the single-cylinder model's), on
        // rotations of jets at several poses and body vectors with and without zero
        // components (a zero component skipped, as there)
        for k in 0..12 {
            let x = k as f64;
            let c = |i: usize, q: f64| JetK::<13>::coord(i, q, 0.3 * q - 0.1 * x);
            let rot = rotation(sin_cos(c(TH, 0.9 * x - 3.0)), sin_cos(c(AX, 1e-3 * (x - 5.0))), sin_cos(c(AY, -7e-4 * x)));
            for rho in [[0.0, 0.0, 0.17 * x], [0.0556 * (0.4 * x).sin(), 0.0556 * (0.4 * x).cos(), 0.12], [-0.02, 0.0, 0.0]] {
                assert_eq!(bits(&rotated(&rot, rho)), bits(&super::super::model::rotate(&rot, rho)));
            }
        }
    }
}

#[cfg(test)]
mod tilt_tests {
    //! The flywheel's tilt as coordinates (docs/model.md section 4.10): its gyroscopic
    //! moment against the hand rule, its inertia counted once, and the coupled crank
    //! train's linear modes against the tilt analysis ([`crate::physics::crank_beam::TiltCoupling`]).
    use super::*;
    use crate::physics::crank_beam::{FlywheelInertia, TiltCoupling};

    fn i4() -> Inline {
        Inline::e6(4, &e6_data::inline::I4_THROWS_DEG, &e6_data::inline::I4_FIRING_ORDER)
    }

    /// The assembled `h` (the inertia terms at `q'' = 0`) of the E6 inline-4 bending with
    /// the tilt, at rest in position (`q = 0`), spinning at `spin` with the rates `rates`
    /// (index, value) besides. The rods and pistons massless: the slopes move the pins, and
    /// through them the rods, whose own Coriolis terms would add to the flywheel's (1.3e-5 of
    /// it on the Y slope at theta = 0).
    fn inertia_terms(spin: f64, rates: &[(usize, f64)]) -> VecK<NI> {
        let mut e = i4();
        e.bending = Some(BendingData::e6());
        e.base.gravity = 0.0;
        (e.base.conrod_mass, e.base.conrod_inertia, e.base.piston_mass, e.base.piston_inertia) = (0.0, 0.0, 0.0, 0.0);
        let body = CrankBody::of(&e).unwrap();
        let q = [0.0; NI];
        let mut v = [0.0; NI];
        v[TH] = spin;
        for &(i, x) in rates {
            v[i] = x;
        }
        let kin = kinematics(&e, &body, &q, &v).unwrap();
        assemble(&e, &body, &kin, &v, &InlineLoads::default(), &InlineLin::default(), false).h
    }

    #[test]
    fn a_slope_rate_of_the_spinning_flywheel_needs_the_hand_rules_gyroscopic_moment() {
        // Independent value, the hand rule: the spin's angular momentum H = J_p Omega n along
        // the flywheel's axis n (Omega about +Z); turning the axis at n' = w x n needs the
        // moment dH/dt = J_p Omega n'. A slope rate w_x about +X (dy/dz' = -w_x: n' = (0,
        // -w_x, 0)) needs -J_p Omega w_x about +Y on the flywheel, whose generalised force is
        // on dx/dz (a turn about +Y); a slope rate w_y about +Y (dx/dz' = w_y: n' = (w_y, 0,
        // 0)) needs +J_p Omega w_y about +X, on dy/dz (a turn about -X) the generalised
        // force -J_p Omega w_y. (The flywheel's gyroscopic moment on the shaft is the
        // opposite: +J_p Omega w_x about +Y.) J_p = 2.454628 kg m^2 (Table 5.2).
        let (jp, omega, w) = (2.454628, 188.5, 0.37);
        let still = inertia_terms(omega, &[]);
        let about_x = inertia_terms(omega, &[(slope(1), -w)]);
        let about_y = inertia_terms(omega, &[(slope(0), w)]);
        let moment_y = about_x[slope(0)] - still[slope(0)];
        let moment_x = -(about_y[slope(1)] - still[slope(1)]);
        eprintln!("slope rate {w} rad/s about X at {omega} rad/s: moment about Y {moment_y} N m (hand {}); about Y: moment about X {moment_x} N m (hand {})", -jp * omega * w, jp * omega * w);
        // measured: 0 and 1.3e-16 relative (round-off): bound 1e-14
        assert!((moment_y / (-jp * omega * w) - 1.0).abs() < 1e-14, "{moment_y}");
        assert!((moment_x / (jp * omega * w) - 1.0).abs() < 1e-14, "{moment_x}");
        // skew, so no work: with both slope rates at once their power against the
        // gyroscopic terms is zero (the quadratic rest, the centripetal terms of each rate
        // alone, taken out)
        let (a, b) = (0.37, -0.23);
        let both = inertia_terms(omega, &[(slope(0), a), (slope(1), b)]);
        let (only_a, only_b) = (inertia_terms(omega, &[(slope(0), a)]), inertia_terms(omega, &[(slope(1), b)]));
        let cross = |i: usize| both[i] - only_a[i] - only_b[i] + still[i];
        let gyro = [0, 1].map(|axis| inertia_terms(omega, &[(slope(1 - axis), [a, b][1 - axis])])[slope(axis)] - still[slope(axis)]);
        let power = a * gyro[0] + b * gyro[1];
        eprintln!("gyroscopic forces {gyro:?} N m, their power {power:e} W (of {:e}), the rates' cross terms {:e} {:e}", (a * gyro[0]).abs(), cross(slope(0)), cross(slope(1)));
        // measured: 0 W (the two terms cancel to the bit): bound 1e-13 of one term
        assert!(power.abs() < 1e-13 * (a * gyro[0]).abs() && gyro[0].abs() > 1.0, "{power:e}");
    }

    #[test]
    fn the_tilting_flywheels_inertia_is_counted_once() {
        // Independent value: untilted (q = 0) the flywheel turns with the rigid body, so the
        // rigid coordinates' mass (theta, X0, Y0, alpha, beta) must be the rigid engine's,
        // whose body carries the flywheel's inertia (and whose mass matrix is checked against
        // the single-cylinder model's): the flywheel's rotary inertia, left out of the rigid
        // body with the tilt and carried by its own rotation, is counted once
        let mut bent = i4();
        bent.bending = Some(BendingData::e6());
        let rigid = i4();
        let (q, v) = ([0.0; NI], [0.0; NI]);
        let mass = |e: &Inline| {
            let body = CrankBody::of(e).unwrap();
            let kin = kinematics(e, &body, &q, &v).unwrap();
            (assemble(e, &body, &kin, &v, &InlineLoads::default(), &InlineLin::default(), false).m, body)
        };
        let (mb, body) = mass(&bent);
        let (mr, _) = mass(&rigid);
        assert_eq!(body.flywheel_rotor, Some(e6_data::inertia::FLYWHEEL_INERTIA));
        for i in [TH, X0, Y0, AX, AY] {
            for j in [TH, X0, Y0, AX, AY] {
                // measured: 4.2e-16 of the diagonal at most (round-off): bound 1e-14
                assert!((mb[i][j] - mr[i][j]).abs() <= 1e-14 * mr[i][i].abs().max(mr[j][j].abs()), "M[{i}][{j}] {} against the rigid engine's {}", mb[i][j], mr[i][j]);
            }
        }
    }

    #[test]
    fn the_flywheels_angular_velocity_is_its_tilted_rotations() {
        // Independent values: (1) the flywheel's axis is the rigid body's turned by its
        // slopes, R_f e_z = R e_z + (dx/dz, dy/dz, 0) to second order in the small angles
        // (the definition of the slopes); (2) its body-frame angular velocity is the one of
        // its rotation matrix, vee(R_f^T dR_f/dt), by central differences of R_f along q(t)
        // = q + v t, and its convective rate (the jets' bias) the central difference of that
        // angular velocity. A general state: spinning, the rigid body tilted, both slopes
        // and their rates
        let mut e = i4();
        e.bending = Some(BendingData::e6());
        let body = CrankBody::of(&e).unwrap();
        let mut q = [0.0; NI];
        let mut v = [0.0; NI];
        (q[TH], q[AX], q[AY], q[slope(0)], q[slope(1)]) = (0.7, 2e-4, -1e-4, 3e-3, -2e-3);
        (v[TH], v[AX], v[AY], v[slope(0)], v[slope(1)], v[bend(3, 1)]) = (188.5, 0.05, -0.03, 0.4, -0.3, 0.02);
        let at = |t: f64| {
            let qt: VecK<NI> = std::array::from_fn(|i| q[i] + v[i] * t);
            kinematics(&e, &body, &qt, &v).unwrap()
        };
        let k0 = at(0.0);
        let axis = [0, 1, 2].map(|i| k0.flywheel_rot[i][2] - k0.rot[i][2]);
        eprintln!("axis change {axis:?} against the slopes ({}, {})", q[slope(0)], q[slope(1)]);
        // measured: 1.1e-8 and 1.8e-9 rad across (the second-order rest, the slopes times the
        // rigid tilt and each other), -6.6e-6 along the axis (the cosines', (3e-3^2 + 2e-3^2)
        // / 2 = 6.5e-6): bounds 3.3e-8 and 2e-5, against slopes of 3e-3 and 2e-3
        assert!((axis[0] - q[slope(0)]).abs() < 3.3e-8 && (axis[1] - q[slope(1)]).abs() < 3.3e-8 && axis[2].abs() < 2e-5, "{axis:?}");
        let dt = 1e-7;
        let omega = |t: f64| {
            let (p, m, c) = (at(t + dt).flywheel_rot, at(t - dt).flywheel_rot, at(t).flywheel_rot);
            // R^T R' is skew: its (2, 1), (0, 2), (1, 0) entries are w_1, w_2, w_3
            let rtd = |i: usize, j: usize| (0..3).map(|k| c[k][i] * (p[k][j] - m[k][j]) / (2.0 * dt)).sum::<f64>();
            [rtd(2, 1), rtd(0, 2), rtd(1, 0)]
        };
        let w_fd = omega(0.0);
        let w = [0, 1, 2].map(|a| k0.flywheel_w[a].w);
        let bias_fd = [0, 1, 2].map(|a| (omega(1e-5)[a] - omega(-1e-5)[a]) / 2e-5);
        let bias = [0, 1, 2].map(|a| k0.flywheel_w[a].bias);
        let norm = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        let bias_norm = (bias[0] * bias[0] + bias[1] * bias[1] + bias[2] * bias[2]).sqrt();
        let err = |x: [f64; 3], y: [f64; 3], n: f64| (0..3).map(|a| (x[a] - y[a]).abs() / n).fold(0.0, f64::max);
        let (err_w, err_bias) = (err(w, w_fd, norm), err(bias, bias_fd, bias_norm));
        eprintln!("w {w:?} against {w_fd:?} ({err_w:e} of |w|); bias {bias:?} against {bias_fd:?} ({err_bias:e} of |w'|)");
        // measured: 6.0e-11 of |w| (the differences' truncation, (w dt)^2 / 6, and round-off),
        // 7.1e-7 of |w'| (the round-off of w's differences over 2e-5 s): bounds 1.8e-10 and
        // 2.1e-6. Against them a wrong sign in the slopes' rotation is 8.5e-6 of |w| (the
        // second-order spin term 2 dx/dz' sin(dy/dz)), a wrong first-order term 3e-3
        assert!(err_w < 1.8e-10, "w {w:?} against {w_fd:?}");
        assert!(err_bias < 2.1e-6, "w' {bias:?} against {bias_fd:?}");
    }

    /// The coupled inline-4's linear modes at a steady spin: the bending with the tilt, the
    /// pistons on ideal guides, the speed prescribed, every throw at a dead centre (theta =
    /// 0), the outer journals on stiff films (1e12 N/m) and the interior ones on `film`
    /// N/m, no damping; linearised by central differences of the assembled `Q - h` (exact
    /// for its quadratic dependence on the rates) about the state, the eigenvalues of the
    /// first-order system by the real Schur decomposition. Returns per mode (frequency Hz,
    /// sense of the flywheel's deflection: +1 forward, -1 backward), by frequency.
    fn crank_train_modes(spin: f64, film: f64, outer_film: f64) -> Vec<(f64, f64)> {
        use nalgebra::{Complex, DMatrix, DVector};
        let mut e = i4();
        e.bending = Some(BendingData::e6());
        e.base.prescribed_speed = true;
        e.base.ideal_piston_guide = true;
        e.base.gravity = 0.0;
        let body = CrankBody::of(&e).unwrap();
        let free = e.free();
        let idx: Vec<usize> = (0..NI_BENT).filter(|&i| free[i]).collect();
        let n = idx.len();
        let mut lin = InlineLin::default();
        for j in 0..5 {
            lin.mb[j] = Some(Linear2::spring(if j == 0 || j == 4 { outer_film } else { film }, 0.0));
        }
        let q0 = [0.0; NI_BENT];
        let mut v0 = [0.0; NI_BENT];
        v0[TH] = spin;
        let eval = |q: &VecK<NI_BENT>, v: &VecK<NI_BENT>| {
            let kin = kinematics(&e, &body, q, v).unwrap();
            assemble(&e, &body, &kin, v, &InlineLoads::default(), &lin, false)
        };
        let at = eval(&q0, &v0);
        let residual = |a: &Asm<NI_BENT>| idx.iter().map(|&i| a.q[i] - a.h[i]).collect::<Vec<f64>>();
        let (dq, dv) = (1e-9, 1e-3);
        let mut k = DMatrix::<f64>::zeros(n, n);
        let mut c = DMatrix::<f64>::zeros(n, n);
        for (col, &j) in idx.iter().enumerate() {
            let (mut qp, mut qm, mut vp, mut vm) = (q0, q0, v0, v0);
            qp[j] += dq;
            qm[j] -= dq;
            vp[j] += dv;
            vm[j] -= dv;
            let (fqp, fqm) = (residual(&eval(&qp, &v0)), residual(&eval(&qm, &v0)));
            let (fvp, fvm) = (residual(&eval(&q0, &vp)), residual(&eval(&q0, &vm)));
            for r in 0..n {
                k[(r, col)] = -(fqp[r] - fqm[r]) / (2.0 * dq);
                c[(r, col)] = -(fvp[r] - fvm[r]) / (2.0 * dv);
            }
        }
        let m = DMatrix::<f64>::from_fn(n, n, |r, col| at.m[idx[r]][idx[col]]);
        let m_inv = m.clone().try_inverse().unwrap();
        let (mk, mc) = (&m_inv * &k, &m_inv * &c);
        // balanced as TiltCoupling::whirl: coordinates by the square root of their mass,
        // rates by a reference frequency
        let rate = (0..n).map(|i| mk[(i, i)].abs()).fold(0.0f64, f64::max).sqrt();
        let scale = |i: usize| {
            let d = m[(i % n, i % n)].abs().sqrt();
            if i < n { d } else { d / rate }
        };
        let a = DMatrix::<f64>::from_fn(2 * n, 2 * n, |r, col| {
            let x = if r < n {
                if col == r + n { 1.0 } else { 0.0 }
            } else if col < n {
                -mk[(r - n, col)]
            } else {
                -mc[(r - n, col - n)]
            };
            x * scale(r) / scale(col)
        });
        let lambdas = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 100_000).unwrap().complex_eigenvalues();
        let ac = a.map(|x| Complex::new(x, 0.0));
        let (fx, fy) = (idx.iter().position(|&i| i == bend(3, 0)).unwrap(), idx.iter().position(|&i| i == bend(3, 1)).unwrap());
        let mut modes: Vec<(f64, f64)> = lambdas
            .iter()
            .filter(|l| l.im > 0.0)
            .map(|lambda| {
                let shift = lambda * Complex::new(1.0 + 1e-9, 1e-9);
                let lu = (&ac - DMatrix::<Complex<f64>>::identity(2 * n, 2 * n) * shift).lu();
                let mut x = DVector::<Complex<f64>>::from_fn(2 * n, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.3));
                for _ in 0..3 {
                    x = lu.solve(&x).unwrap();
                    let norm = x.norm();
                    x /= Complex::new(norm, 0.0);
                }
                let (px, py) = (x[fx], x[fy]);
                (lambda.im / (2.0 * std::f64::consts::PI), 2.0 * (px * py.conj()).im / (px.norm_sqr() + py.norm_sqr()))
            })
            .collect();
        modes.sort_by(|p, q| p.0.total_cmp(&q.0));
        modes
    }

    #[test]
    fn the_coupled_crank_trains_flywheel_mode_is_the_tilt_analysis_whirl() {
        // Independent value: TiltCoupling::whirl, the beam condensed onto the interior
        // journals and the flywheel's deflection and slope with the condensed mass (17.42 kg
        // at each pin, the flywheel's 85.23 kg and J_d = 1.32959 kg m^2) and the skew
        // gyroscopic matrix J_p Omega written by hand, the outer journals held, 5e8 N/m at the
        // interior ones: 104.3 Hz at rest, 125.7 Hz forward and 86.3 Hz backward at 1800 rpm
        // (docs/model.md section 4.10)
        let beam = i4().beam(&BendingData::e6()).unwrap();
        let tilt = TiltCoupling::of(&beam).unwrap();
        let fw = FlywheelInertia::e6();
        let film = 5e8;
        let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
        for rpm in [0.0, 1800.0] {
            let spin = rpm * std::f64::consts::PI / 30.0;
            let analysis = |throw_mass: f64| {
                let whirls = tilt.whirl(&tilt.condensed_mass(throw_mass, &fw), film, fw.polar, spin).unwrap();
                let first = |forward: bool| whirls.iter().find(|w| spin == 0.0 || w.is_forward() == forward).map(|w| hz(w.frequency)).unwrap();
                (first(true), first(false))
            };
            let (forward, backward) = analysis(17.42);
            let modes = crank_train_modes(spin, film, 1e12);
            let stiffer = crank_train_modes(spin, film, 1e13);
            let light = analysis(14.96);
            eprintln!("{rpm} rpm: analysis {forward:.6} / {backward:.6} Hz (segments alone at the pins {light:?}); crank train {:?}; outer films 1e13: {:?}", &modes[..4], &stiffer[..2]);
            // the two lowest modes are the flywheel's; at rest one per plane, spinning the
            // backward whirl below and the forward above
            for (mode, sense) in modes[..2].iter().zip([-1.0, 1.0]) {
                let hand = if sense > 0.0 { forward } else { backward };
                // How close, and why not closer. The crank train differs from the analysis in
                // two ways. (1) Its outer journals are on films (1e12 N/m) rather than held,
                // so the rigid body takes part a little and the mode is lower: at rest the
                // Y plane's mode is 5.25e-5 below the analysis, 5.3e-6 below with films ten
                // times stiffer (it falls as the films' compliance). (2) Along X a pin at a
                // dead centre carries its segment but only part of its rod (which swings about
                // the piston pin) and not the piston (on its guide): the X plane is lighter
                // than the analysis's 17.42 kg at each pin, its mode lies between the analysis
                // with the whole throw and with the segment alone (14.96 kg), and spinning
                // both planes take part. Measured at 1e12 N/m: at rest -5.25e-5 (Y) and
                // +5.4e-5 (X), at 1800 rpm -2.4e-6 backward and +5.5e-6 forward (the two
                // causes nearly cancel): bound 1.6e-4
                let off = mode.0 / hand - 1.0;
                assert!(off.abs() < 1.6e-4, "{rpm} rpm: {} Hz against the analysis's {hand} Hz ({off:e})", mode.0);
                if spin > 0.0 {
                    // measured: |sense| 1 - 2.1e-7 (a circular whirl): bound 1e-6
                    assert!((mode.1 - sense).abs() < 1e-6, "{rpm} rpm: the {} Hz whirl's sense {}", mode.0, mode.1);
                }
            }
            // with the outer films ten times stiffer cause (1) is a tenth and each mode lies
            // between the analysis with the whole throw and with the segment alone at the pins
            // (cause (2)), to the outer films' share left (5.3e-6 at rest: bound 1.6e-5)
            let bracket = [(backward, light.1), (forward, light.0)];
            for (i, mode) in stiffer[..2].iter().enumerate() {
                let (a, b) = if spin > 0.0 { bracket[i] } else { (forward, light.0) };
                let (lo, hi) = (a.min(b) * (1.0 - 1.6e-5), a.max(b) * (1.0 + 1.6e-5));
                assert!(lo <= mode.0 && mode.0 <= hi, "{rpm} rpm, outer films 1e13: {} Hz outside [{lo}, {hi}] Hz", mode.0);
            }
        }
    }
}

#[cfg(test)]
#[path = "inline_coupled_tests.rs"]
mod coupled_torsion_tests;
