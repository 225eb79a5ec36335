//! The crank-train multi-body model: parameters, the kinematic map from the
//! generalised coordinates to the bodies, and the projected equations of
//! motion `M(q) q'' + h(q, q') = Q(t, q, q')` (TMT method; thesis ch. 3;
//! docs/model.md section 4.1, the flexible coordinates in 4.2-4.4).
//!
//! Generalised coordinates `q` (indices [`TH`] .. [`BY`], `N` = 13):
//!
//! | index | coordinate | meaning |
//! |---|---|---|
//! | `TH` | `theta` | crank rotation about the body axis, rad (section 1: `x_c = -r sin theta`, `y_c = r cos theta`) |
//! | `X0`, `Y0` | | crank-body axis point in the throw plane (z = 0), X/Y displacement, m |
//! | `AX`, `AY` | `alpha`, `beta` | tilt of the crank body about global X, then Y, rad |
//! | `XP` | `x_p` | lateral pin displacement from the cylinder axis `x = -delta`, m |
//! | `GP` | `gamma` | piston tilt about +Z (right-handed), rad |
//! | `ET` | `eta` | flywheel twist against the crank throw about the body axis, rad (`flexible` only) |
//! | `B1` | `b_1` | crankshaft bending mode 1 (in the throw plane, 420.5 Hz free-free): elastic crank-pin deflection along body `y`, m (`flexible` + `crank_bending`, floating bearings) |
//! | `B2` | `b_2` | crankshaft bending mode 2 (normal to the throw plane, 516.0 Hz free-free): elastic crank-pin deflection along body `x`, m (as `B1`) |
//! | `RB` | `c` | connecting-rod bending mode in the swing plane (1086.7 Hz free-free): elastic mid-span deflection relative to the chord of the end centres, along the rod's transverse axis, m (`flexible` + `conrod_bending`, floating bearings) |
//! | `BX`, `BY` | `e_x`, `e_y` | crank-pin centre relative to the rod's big-end eye centre, global X/Y, m (floating big end, `ideal_big_end = false`; locked at 0 otherwise) |
//!
//! Crank body `R = Ry(beta) Rx(alpha) Rz(theta)`, body point `rho` at `O + R rho`,
//! `O = (X0, Y0, 0)`; journals at `(0, 0, z_mb1)`, `(0, 0, z_mb2)`. The rod closes the
//! loop exactly, `P_x = -delta + x_p`, `P_y = E_y + sqrt(L^2 - (P_x - E_x)^2)` from the
//! big-end eye centre `E = B - (e_x, e_y)` (`E = B` with the ideal big end): no
//! constraint equations, no drift.
//!
//! Signs of the forces (virtual work through the Jacobians of their points): gas
//! force `-f_gas` along Y and the axial frictions along Y at the pin; skirt forces
//! `f_tt`, `f_bt` push towards -X, `f_ta`, `f_ba` towards +X; `mb*_fx/fy` on the
//! journal centres; `be_fx/fy` (rod frame) on the crank pin relative to the eye, through the
//! rod-frame eccentricity jets [`Kinematics::big_end`], `be_torque` on the crank about the
//! axis and its reaction on the rod (docs/model.md section 4.7); `mb*_torque` and the load `-T_load(omega)` about the body axis (a
//! friction torque opposing positive omega is negative, docs/model.md section 1);
//! test springs and the linearised coupling forces `F = F_ext + K (x - x_ref) + C (x' -
//! v_ref)` go through [`Linear2`] and into Newton's matrix. Idealisations lock
//! coordinates (their rows become reactions): `ideal_bearings` `X0, Y0, alpha, beta`
//! (and the bending modes), `ideal_piston_guide` `x_p, gamma`, `prescribed_speed`
//! `theta = theta_0 + omega_0 t`. [`Params::validate`] refuses inertia data no rigid
//! body can have. [`Assembled::power`] splits the power into the work groups
//! [`WORK_NAMES`] (section 4.5).
//!
//! Architecture invariant: plain functions and data, SI units, no FMI types.

use e6_data::admissibility::Inadmissible;
use super::jet::{Jet, JetK, Rate, N};
use super::linalg::{Lu, Mat, Vec7};
use super::table::LoadTorque;
use serde::{Deserialize, Serialize};

pub const TH: usize = 0;
pub const X0: usize = 1;
pub const Y0: usize = 2;
pub const AX: usize = 3;
pub const AY: usize = 4;
pub const XP: usize = 5;
pub const GP: usize = 6;
/// Flywheel twist relative to the crank throw about the body axis (`flexible`; else locked at 0).
pub const ET: usize = 7;
/// First crankshaft bending mode (in the throw plane), scaled to the crank-pin
/// deflection along body `+y` in m ([`CRANK_BENDING_MODES`]`[0]`; locked unless
/// [`Params::bending_active`]).
pub const B1: usize = 8;
/// Second crankshaft bending mode (normal to the throw plane), scaled to the
/// crank-pin deflection along body `+x` in m ([`CRANK_BENDING_MODES`]`[1]`).
pub const B2: usize = 9;

/// Connecting-rod bending mode in the swing plane (coordinate [`RB`]): mid-span
/// deflection relative to the chord of the end centres, per unit coordinate 1 m.
/// Translations per unit coordinate in the rod frame (`x` transverse in the swing
/// plane, `y` along the rod from the big end to the small end).
pub const RB: usize = 10;

/// Floating big end (coordinates [`BX`], [`BY`]): the crank-pin centre relative to the
/// connecting rod's big-end eye centre, global X and Y, m (locked at 0 unless
/// `ideal_big_end = false`; docs/model.md section 4.7).
pub const BX: usize = 11;
/// See [`BX`].
pub const BY: usize = 12;

/// One free-free elastic mode of the connecting rod in its mean-axis frame (rod
/// frame: big-end centre at the origin, `y` towards the small end, `x` in the swing
/// plane; flexbody's `e6::conrod` part frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConrodMode {
    /// Free-free natural frequency, Hz.
    pub frequency_hz: f64,
    /// Modal mass for this scaling, kg.
    pub modal_mass: f64,
    /// In-plane deflection `(x, y)` of the big-end centre per unit coordinate.
    pub big_end: [f64; 2],
    /// In-plane deflection `(x, y)` of the small-end centre per unit coordinate.
    pub small_end: [f64; 2],
    /// Rod-frame `y` of the shank node whose deflection relative to the chord defines
    /// the scaling (the node nearest mid-span), m.
    pub scaling_node_y: f64,
}

/// The connecting rod's first free-free bending mode in the swing plane, from the tuned
/// E6 beam model (`flexbody::e6::conrod(&ConrodDims::default())`, consistent mass,
/// `Part::free_modes`, mode 8 = the second elastic mode after the six rigid-body modes;
/// the first elastic mode, 577.2 Hz, bends out of the swing plane). Scaled so that the
/// shank node at `y = 120.19 mm` (0.46 mm from mid-span) deflects by 1 m relative to the
/// straight line through the deflected end centres, positive along rod `+x`; modal mass
/// `1 / s^2` of the mass-normalised mode (`s` = 1.41854 its mid-span deflection relative
/// to the chord). The axial components at the end centres (round-off, below 3e-14) are
/// set to 0. Recomputed from flexbody by `tests/conrod_bending.rs`. The constants belong
/// to the E6 rod (241.3 mm): they do not follow `conrod_length`.
pub const CONROD_BENDING_MODE: ConrodMode = ConrodMode {
    frequency_hz: 1086.7100973997,
    modal_mass: 0.4969552568,
    big_end: [-1.232493372330e-1, 0.0],
    small_end: [-3.697409079126e-1, 0.0],
    scaling_node_y: 0.12019375,
};

/// One free-free elastic mode of the crankshaft in its mean-axis (Tisserand) body
/// frame, scaled so that the crank pin deflects by 1 m along the mode's dominant
/// direction per unit coordinate. Deflections are translations per unit coordinate
/// in the crank body frame (`x`, `y` = throw direction, `z` = axis towards the
/// flywheel), which coincides with the part frame of `flexbody::e6::crankshaft`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BendingMode {
    /// Free-free natural frequency, Hz.
    pub frequency_hz: f64,
    /// Modal mass for this scaling, kg (`1 / phi_pin^2` of the mass-normalised mode).
    pub modal_mass: f64,
    /// Deflection of the front main-journal centre (`z = -70 mm`).
    pub main_front: [f64; 3],
    /// Deflection of the crank-pin centre (`(0, r, 0)`).
    pub crank_pin: [f64; 3],
    /// Deflection of the flywheel-end main-journal centre (`z = +70 mm`).
    pub main_rear: [f64; 3],
    /// Deflection of the flywheel seat (`z = +180 mm`): documented, not applied
    /// (the flywheel rides on the body frame, docs/model.md section 4.3).
    pub flywheel_seat: [f64; 3],
}

/// The first two free-free bending modes of the tuned E6 crankshaft beam model
/// (`flexbody::e6::crankshaft(&CrankshaftDims::default())`, consistent mass,
/// `Part::free_modes`, modes 7 and 8 after the six rigid-body modes): mode 1 bends
/// in the throw plane (420.5 Hz; thesis Table 6.3 FE 415 Hz), mode 2 normal to it
/// (516.0 Hz; thesis 513 Hz). Signs: mode 1 positive moves the pin along `+y`
/// (outwards along the throw), mode 2 along `+x`. Components below 1e-13 of the
/// pin deflection (round-off of the symmetric beam model) are set to 0. Recomputed
/// from flexbody and compared by `tests/bending_modes.rs`. They belong to the E6
/// geometry (crank radius 55.5625 mm, journals at -/+70 mm, flywheel seat at 180 mm):
/// they do not follow changes of `crank_radius`, `mb*_z` or `flywheel_z`.
pub const CRANK_BENDING_MODES: [BendingMode; 2] = [
    BendingMode {
        frequency_hz: 420.5010804371,
        modal_mass: 47.6336024696,
        main_front: [0.0, 2.278851359055e-2, 8.295088837367e-1],
        crank_pin: [0.0, 1.0, 2.405128745329e-2],
        main_rear: [0.0, 9.563714969524e-2, -7.233902235367e-1],
        flywheel_seat: [0.0, -2.450595623719, -7.250952864843e-1],
    },
    BendingMode {
        frequency_hz: 515.9708574513,
        modal_mass: 24.5826119127,
        main_front: [8.085118907006e-2, 0.0, 0.0],
        crank_pin: [1.0, 0.0, 0.0],
        main_rear: [9.832676006551e-2, 0.0, 0.0],
        flywheel_seat: [-2.046791371374, 0.0, 0.0],
    },
];

/// Default torsional stiffness between the crank throw and the flywheel, N m/rad:
/// the two-inertia equivalent `k = (2 pi f)^2 I_c I_f / (I_c + I_f)` of the flexbody
/// assembly's torsional mode (crankshaft beam model of `flexbody::e6` with the Table 5.2
/// flywheel on its seat, `flexbody::frf::full_model_torsional_hz`: f = TORSION_HZ_FLEXBODY),
/// with `I_c` the crankshaft's inertia about its axis (Table 5.2 Iz, read about the axis:
/// `e6_data::inertia::CRANKSHAFT_INERTIA`; the crank train's `crankshaft_izz` about the
/// centre of mass plus `m |c|^2`, [`Params::crankshaft_axis_inertia`]) and `I_f` the
/// flywheel's (Table 5.2). Checked by `tests/flexible.rs`.
pub const TORSION_HZ_FLEXBODY: f64 = 735.93;
pub const TORSION_STIFFNESS_DEFAULT: f64 = {
    let w = 2.0 * std::f64::consts::PI * TORSION_HZ_FLEXBODY;
    let (ic, iflw) = (e6_data::inertia::CRANKSHAFT_INERTIA[2], e6_data::inertia::FLYWHEEL_INERTIA[2]);
    w * w * ic * iflw / (ic + iflw)
};

/// Gyroscopic coupling of the two bending modes by the crankshaft's spin, kg: the skew
/// part of flexbody's `G_z = Phi^T M E_z Phi` (`flexbody::modal`; mass-normalised modes,
/// consistent FE mass) in the pin-deflection scaling,
/// `g = (G_z[0][1] - G_z[1][0]) / (phi_pin_1 phi_pin_2)` with the signed pin components
/// `phi_pin_1 = -0.144892` (y), `phi_pin_2 = 0.201691` (x) of the mass-normalised modes.
/// The modal forces are `Q_1 = -w3 g b_2'`, `Q_2 = +w3 g b_1'` (power-free). Recomputed
/// by `tests/bending_modes.rs`.
pub const BENDING_GYROSCOPIC: f64 = 53.23022104984;

/// A refused parameter: `(FMI name, value, reason)`.
fn refuse(name: &str, value: f64, reason: impl Into<String>) -> Inadmissible {
    Inadmissible::new(name, value, reason)
}

/// Model parameters (SI units). Defaults: [`Params::e6`].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Params {
    pub crank_radius: f64,
    pub conrod_length: f64,
    /// Crank offset `delta` towards the major thrust side (cylinder axis at `x = -delta`).
    pub crank_offset: f64,
    pub piston_mass: f64,
    /// Piston moment of inertia about the pin axis (Z) through its centre of mass.
    pub piston_inertia: f64,
    pub piston_com_above_pin: f64,
    pub skirt_top_above_pin: f64,
    pub skirt_bottom_below_pin: f64,
    pub pin_below_crown: f64,
    pub conrod_mass: f64,
    /// Conrod moment of inertia about Z through its centre of mass.
    pub conrod_inertia: f64,
    /// Distance of the conrod centre of mass from the big end, along the rod.
    pub conrod_com_from_big_end: f64,
    pub crankshaft_mass: f64,
    /// Crankshaft principal inertias about its centre of mass in the body frame (x, y = throw direction, z = axis).
    pub crankshaft_inertia: [f64; 3],
    /// Crankshaft centre of mass in the body frame (y along the throw).
    pub crankshaft_com: [f64; 3],
    pub flywheel_mass: f64,
    pub flywheel_inertia: [f64; 3],
    pub flywheel_z: f64,
    pub mb1_z: f64,
    pub mb2_z: f64,
    /// Gravitational acceleration along -Y (0 = off).
    pub gravity: f64,
    pub ideal_bearings: bool,
    pub ideal_piston_guide: bool,
    pub prescribed_speed: bool,
    pub theta_initial: f64,
    pub speed_initial: f64,
    /// Initial journal centres `[mb1, mb2]` x `[x, y]` (ignored with ideal bearings).
    pub journal_initial: [[f64; 2]; 2],
    /// Isotropic linear spring at each journal (test mode), N/m.
    pub support_stiffness: f64,
    pub support_damping: f64,
    /// Lateral linear spring at each skirt edge (test mode), N/m.
    pub guide_stiffness: f64,
    pub guide_damping: f64,
    pub load: LoadTorque,
    /// Flexible crankshaft torsion: the flywheel twists against the crank throw by
    /// the coordinate [`ET`] on a torsional spring (docs/model.md section 4.2).
    pub flexible: bool,
    /// Torsional stiffness between the throw and the flywheel, N m/rad.
    pub torsion_stiffness: f64,
    /// Modal damping ratio of the torsional mode (1 %).
    pub torsion_damping_ratio: f64,
    /// With `flexible`: also the crankshaft's two bending modes [`B1`], [`B2`]
    /// (active only on floating bearings, see [`Params::bending_active`]).
    pub crank_bending: bool,
    /// Modal damping ratio of the bending modes (1 %).
    pub bending_damping_ratio: f64,
    /// With `flexible`: also the connecting rod's bending mode in the swing plane
    /// [`RB`] (see [`Params::conrod_bending_active`]).
    pub conrod_bending: bool,
    /// Modal damping ratio of the connecting-rod bending mode (1 %).
    pub conrod_damping_ratio: f64,
    /// The big end as an ideal revolute joint (`true`, the thesis model); `false`: the
    /// crank pin floats in the big-end clearance on the coordinates [`BX`], [`BY`] under
    /// the big-end bearing's inputs `be_fx`, `be_fy`, `be_torque` (docs/model.md section 4.7).
    pub ideal_big_end: bool,
}

impl Params {
    /// The Ricardo E6 defaults of docs/model.md section 2 (and its assumed geometry).
    pub fn e6() -> Params {
        use e6_data::{engine, inertia, layout};
        Params {
            crank_radius: engine::CRANK_RADIUS,
            conrod_length: engine::CONROD_LENGTH,
            crank_offset: engine::CRANK_OFFSET,
            piston_mass: inertia::PISTON_MASS,
            piston_inertia: inertia::PISTON_INERTIA[2],
            piston_com_above_pin: layout::PISTON_COM_ABOVE_PIN,
            skirt_top_above_pin: layout::SKIRT_TOP_ABOVE_PIN,
            skirt_bottom_below_pin: layout::SKIRT_BOTTOM_BELOW_PIN,
            pin_below_crown: layout::PIN_BELOW_CROWN,
            conrod_mass: inertia::CONROD_MASS,
            conrod_inertia: inertia::CONROD_IZZ_COM,
            conrod_com_from_big_end: inertia::CONROD_COM_FROM_BIG_END,
            crankshaft_mass: inertia::CRANKSHAFT_MASS,
            crankshaft_inertia: inertia::CRANKSHAFT_INERTIA_COM,
            crankshaft_com: inertia::CRANKSHAFT_COM,
            flywheel_mass: inertia::FLYWHEEL_MASS,
            flywheel_inertia: inertia::FLYWHEEL_INERTIA,
            flywheel_z: layout::FLYWHEEL_Z,
            mb1_z: layout::MB1_Z,
            mb2_z: layout::MB2_Z,
            gravity: engine::GRAVITY,
            ideal_bearings: false,
            ideal_piston_guide: false,
            prescribed_speed: false,
            theta_initial: 0.0,
            speed_initial: engine::SPEED,
            journal_initial: [[0.0; 2]; 2],
            support_stiffness: 0.0,
            support_damping: 0.0,
            guide_stiffness: 0.0,
            guide_damping: 0.0,
            load: LoadTorque::Constant(0.0),
            flexible: false,
            torsion_stiffness: TORSION_STIFFNESS_DEFAULT,
            torsion_damping_ratio: e6_data::flexible::DAMPING_RATIO,
            crank_bending: true,
            bending_damping_ratio: e6_data::flexible::DAMPING_RATIO,
            conrod_bending: true,
            conrod_damping_ratio: e6_data::flexible::DAMPING_RATIO,
            ideal_big_end: true,
        }
    }

    /// Whether the bending coordinates [`B1`], [`B2`] are free: `flexible`,
    /// `crank_bending` and floating bearings. With `ideal_bearings` the frame
    /// coordinates are locked, and holding the mean axis is not holding the
    /// journals (they deflect with the modes), so the bending modes are locked
    /// too: an ideal bearing for a flexible shaft would need the journal positions
    /// as constraints, which this minimal-coordinate model does not have.
    pub fn bending_active(&self) -> bool {
        self.flexible && self.crank_bending && !self.ideal_bearings
    }

    /// Whether the connecting-rod bending coordinate [`RB`] is free: `flexible`,
    /// `conrod_bending` and floating bearings. The rod mode itself would be well posed on
    /// ideal bearings (its ends are joint points of the exact loop closure); it follows
    /// the crankshaft modes' rule so that `flexible` on `ideal_bearings` is the
    /// torsion-only model (pinned by `tests/rigid_snapshot.rs`).
    pub fn conrod_bending_active(&self) -> bool {
        self.flexible && self.conrod_bending && !self.ideal_bearings
    }

    /// Modal stiffness `m_c (2 pi f_c)^2` (N/m) and damping `2 zeta m_c 2 pi f_c` (N s/m)
    /// of the connecting-rod mode in the mid-span scaling of [`CONROD_BENDING_MODE`].
    pub fn conrod_stiffness_damping(&self) -> (f64, f64) {
        modal_stiffness_damping(CONROD_BENDING_MODE.modal_mass, CONROD_BENDING_MODE.frequency_hz, self.conrod_damping_ratio)
    }

    /// Modal stiffness `m_i (2 pi f_i)^2` (N/m) and damping `2 zeta m_i 2 pi f_i`
    /// (N s/m) of bending mode `i` in the pin-deflection scaling of [`CRANK_BENDING_MODES`].
    pub fn bending_stiffness_damping(&self, i: usize) -> (f64, f64) {
        let mode = &CRANK_BENDING_MODES[i];
        modal_stiffness_damping(mode.modal_mass, mode.frequency_hz, self.bending_damping_ratio)
    }

    /// The crankshaft's inertia about the crank axis: `crankshaft_izz` (about its centre
    /// of mass) plus `m (x_c^2 + y_c^2)` of the offset centre of mass (parallel axes), kg m^2.
    pub fn crankshaft_axis_inertia(&self) -> f64 {
        let [x, y, _] = self.crankshaft_com;
        self.crankshaft_inertia[2] + self.crankshaft_mass * (x * x + y * y)
    }

    /// Torsional damping `c = 2 zeta sqrt(k I_c I_f / (I_c + I_f))` (modal damping of
    /// the two-inertia torsional mode of crankshaft and flywheel), N m s/rad.
    pub fn torsion_damping(&self) -> f64 {
        let (ic, iflw) = (self.crankshaft_axis_inertia(), self.flywheel_inertia[2]);
        2.0 * self.torsion_damping_ratio * (self.torsion_stiffness * ic * iflw / (ic + iflw)).sqrt()
    }

    /// Length of the leading block of coordinates the equations are needed on: the
    /// seven rigid-body coordinates (their locked rows give the reactions) and every
    /// free coordinate. The coordinates beyond it are locked at rest.
    pub fn active_len(&self) -> usize {
        let free = self.free();
        (0..N).rev().find(|&i| free[i]).map_or(0, |i| i + 1).max(7)
    }

    /// Which coordinates are free (not locked by an idealisation).
    pub fn free(&self) -> [bool; N] {
        let mut f = [true; N];
        if self.prescribed_speed {
            f[TH] = false;
        }
        if self.ideal_bearings {
            for k in [X0, Y0, AX, AY] {
                f[k] = false;
            }
        }
        if self.ideal_piston_guide {
            f[XP] = false;
            f[GP] = false;
        }
        f[ET] = self.flexible;
        let bend = self.bending_active();
        f[B1] = bend;
        f[B2] = bend;
        f[RB] = self.conrod_bending_active();
        f[BX] = !self.ideal_big_end;
        f[BY] = !self.ideal_big_end;
        f
    }

    /// Check the parameters; on refusal `(name, value, reason)` with FMI names.
    /// Besides signs and geometry, inertia data must be physically possible
    /// (`e6_data::admissibility`): the principal moments of the crankshaft and the
    /// flywheel about their centres of mass satisfy the triangle inequalities, and the
    /// rod's inertia about its centre of mass is at most `m a b` (centre of mass `a`
    /// from the big end, `b = L - a` from the small end). The piston enters as a planar
    /// body (`piston_inertia` about the pin axis only): no triangle check is possible.
    pub fn validate(&self) -> Result<(), Inadmissible> {
        let pos = |name: &str, v: f64| if v > 0.0 && v.is_finite() { Ok(()) } else { Err(refuse(name, v, "must be positive")) };
        let nonneg = |name: &str, v: f64| if v >= 0.0 && v.is_finite() { Ok(()) } else { Err(refuse(name, v, "must be >= 0")) };
        let fin = |name: &str, v: f64| if v.is_finite() { Ok(()) } else { Err(refuse(name, v, "must be finite")) };
        pos("crank_radius", self.crank_radius)?;
        pos("conrod_length", self.conrod_length)?;
        nonneg("crank_offset", self.crank_offset)?;
        if self.crank_radius + self.crank_offset >= self.conrod_length {
            return Err(refuse("conrod_length", self.conrod_length, "must exceed crank_radius + crank_offset (the mechanism would lock)"));
        }
        let free = self.free();
        if free[XP] {
            pos("piston_mass", self.piston_mass)?;
            pos("piston_inertia", self.piston_inertia)?;
        } else {
            nonneg("piston_mass", self.piston_mass)?;
            nonneg("piston_inertia", self.piston_inertia)?;
        }
        fin("piston_com_above_pin", self.piston_com_above_pin)?;
        nonneg("skirt_top_above_pin", self.skirt_top_above_pin)?;
        nonneg("skirt_bottom_below_pin", self.skirt_bottom_below_pin)?;
        if free[XP] && self.skirt_top_above_pin + self.skirt_bottom_below_pin <= 0.0 {
            return Err(refuse("skirt_bottom_below_pin", self.skirt_bottom_below_pin, "skirt edges must not coincide"));
        }
        nonneg("pin_below_crown", self.pin_below_crown)?;
        if free[BX] {
            // the floating big end's coordinates carry the rod's (and piston's) mass
            pos("conrod_mass", self.conrod_mass)?;
        } else {
            nonneg("conrod_mass", self.conrod_mass)?;
        }
        nonneg("conrod_inertia", self.conrod_inertia)?;
        fin("conrod_com_from_big_end", self.conrod_com_from_big_end)?;
        pos("crankshaft_mass", self.crankshaft_mass)?;
        let names = ["crankshaft_ixx", "crankshaft_iyy", "crankshaft_izz"];
        for (n, v) in names.iter().zip(self.crankshaft_inertia) {
            pos(n, v)?;
        }
        for (n, v) in ["crankshaft_com_x", "crankshaft_com_y", "crankshaft_com_z"].iter().zip(self.crankshaft_com) {
            fin(n, v)?;
        }
        nonneg("flywheel_mass", self.flywheel_mass)?;
        for (n, v) in ["flywheel_ixx", "flywheel_iyy", "flywheel_izz"].iter().zip(self.flywheel_inertia) {
            nonneg(n, v)?;
        }
        let named = |e: Inadmissible, names: [&str; 3]| {
            // "<parameter>[k]" -> the FMI name of component k
            let k = e.parameter.rsplit('[').next().and_then(|t| t.trim_end_matches(']').parse::<usize>().ok()).unwrap_or(0).min(2);
            refuse(names[k], e.value, e.reason)
        };
        e6_data::admissibility::principal_moments("crankshaft_inertia", self.crankshaft_inertia)
            .map_err(|e| named(e, ["crankshaft_ixx", "crankshaft_iyy", "crankshaft_izz"]))?;
        e6_data::admissibility::principal_moments("flywheel_inertia", self.flywheel_inertia)
            .map_err(|e| named(e, ["flywheel_ixx", "flywheel_iyy", "flywheel_izz"]))?;
        e6_data::admissibility::rod_between_pins("conrod_inertia", self.conrod_mass, self.conrod_inertia, self.conrod_com_from_big_end, self.conrod_length)?;
        fin("flywheel_z", self.flywheel_z)?;
        fin("mb1_z", self.mb1_z)?;
        fin("mb2_z", self.mb2_z)?;
        if !(self.mb2_z > self.mb1_z) {
            return Err(refuse("mb2_z", self.mb2_z, "must be greater than mb1_z"));
        }
        nonneg("gravity_acceleration", self.gravity)?;
        fin("theta_initial", self.theta_initial)?;
        fin("speed_initial", self.speed_initial)?;
        for (n, v) in ["mb1_x_initial", "mb1_y_initial", "mb2_x_initial", "mb2_y_initial"].iter().zip(self.journal_initial.concat()) {
            fin(n, v)?;
        }
        let span = self.mb2_z - self.mb1_z;
        let (dx, dy) = (self.journal_initial[1][0] - self.journal_initial[0][0], self.journal_initial[1][1] - self.journal_initial[0][1]);
        if dx.hypot(dy) >= 0.1 * span {
            return Err(refuse("mb2_y_initial", self.journal_initial[1][1], "initial journal positions imply a crank tilt above 0.1 rad"));
        }
        if self.flexible {
            pos("torsion_stiffness", self.torsion_stiffness)?;
            nonneg("torsion_damping_ratio", self.torsion_damping_ratio)?;
            pos("crankshaft_izz", self.crankshaft_inertia[2])?;
            pos("flywheel_izz", self.flywheel_inertia[2])?;
            nonneg("bending_damping_ratio", self.bending_damping_ratio)?;
            nonneg("conrod_damping_ratio", self.conrod_damping_ratio)?;
            if self.flywheel_inertia[0] != self.flywheel_inertia[1] {
                return Err(refuse("flywheel_iyy", self.flywheel_inertia[1], "must equal flywheel_ixx with flexible = true (axisymmetric flywheel)"));
            }
        }
        nonneg("support_stiffness", self.support_stiffness)?;
        nonneg("support_damping", self.support_damping)?;
        nonneg("guide_stiffness", self.guide_stiffness)?;
        nonneg("guide_damping", self.guide_damping)?;
        if let LoadTorque::Constant(t) = self.load {
            fin("load_torque", t)?;
        }
        Ok(())
    }

    /// Coordinates `(X0, Y0, alpha, beta)` that put the journal centres at
    /// `journal_initial` (exact inverse of the journal map in [`kinematics`]).
    pub fn initial_crank_pose(&self) -> [f64; 4] {
        let [[x1, y1], [x2, y2]] = self.journal_initial;
        let span = self.mb2_z - self.mb1_z;
        let sa = -(y2 - y1) / span;
        let alpha = sa.asin();
        let sbca = (x2 - x1) / span;
        let beta = (sbca / alpha.cos()).asin();
        [x1 - self.mb1_z * sbca, y1 + self.mb1_z * sa, alpha, beta]
    }

    /// Pin height at top dead centre with centred journals: `sqrt((L + r)^2 - delta^2)`.
    pub fn pin_y_tdc(&self) -> f64 {
        ((self.conrod_length + self.crank_radius).powi(2) - self.crank_offset.powi(2)).sqrt()
    }
}

/// Number of load inputs.
pub const N_LOADS: usize = 16;

/// Number of work accumulators (the energy balance, [`Assembled::power`]).
pub const N_WORK: usize = 9;
/// Work of the gas force on the piston.
pub const W_GAS: usize = 0;
/// Work of the load (dynamometer) torque: negative when it absorbs.
pub const W_LOAD: usize = 1;
/// Work of the front main bearing's force and torque inputs (with their linearisation).
pub const W_MB1: usize = 2;
/// Work of the flywheel-end main bearing's force and torque inputs.
pub const W_MB2: usize = 3;
/// Work of the skirt inputs on the piston: normal forces (with their linearisation) and friction.
pub const W_SKIRT: usize = 4;
/// Work of the ring friction.
pub const W_RING: usize = 5;
/// Work of the internal dampers: modal damping of the torsion, bending and rod modes and
/// the test-mode dampers (`support_damping`, `guide_damping`).
pub const W_DAMPING: usize = 6;
/// Work of the speed control's drive torque (`prescribed_speed`).
pub const W_DRIVE: usize = 7;
/// Work of the big-end bearing's force and torque inputs (with their linearisation) on
/// crank pin and rod together: the power `F_r . e_r' + T (w3 - phi')` in the rod frame
/// (0 with the ideal big end).
pub const W_BE: usize = 8;
/// FMI output names of the work accumulators, in index order.
pub const WORK_NAMES: [&str; N_WORK] = ["work_gas", "work_load", "work_mb1", "work_mb2", "work_skirt", "work_ring", "work_damping", "work_drive", "work_be"];

/// The unit's force inputs (docs/model.md section 8), SI.
#[derive(Copy, Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Loads {
    pub f_gas: f64,
    pub mb1_fx: f64,
    pub mb1_fy: f64,
    pub mb1_torque: f64,
    pub mb2_fx: f64,
    pub mb2_fy: f64,
    pub mb2_torque: f64,
    pub skirt_f_tt: f64,
    pub skirt_f_ta: f64,
    pub skirt_f_bt: f64,
    pub skirt_f_ba: f64,
    pub skirt_friction: f64,
    pub ring_friction: f64,
    /// Big-end bearing force on the crank pin, rod frame `x` (transverse) and `y` (along
    /// the rod towards the small end); the reaction acts on the rod (ignored with the ideal big end).
    pub be_fx: f64,
    pub be_fy: f64,
    /// Big-end bearing torque on the crank pin about +Z (friction opposing the relative
    /// speed `w3 - phi' > 0` is negative); the rod takes `-be_torque - (e x F)_z`.
    pub be_torque: f64,
}

impl Loads {
    pub fn from_array(a: &[f64; N_LOADS]) -> Loads {
        Loads {
            f_gas: a[0],
            mb1_fx: a[1],
            mb1_fy: a[2],
            mb1_torque: a[3],
            mb2_fx: a[4],
            mb2_fy: a[5],
            mb2_torque: a[6],
            skirt_f_tt: a[7],
            skirt_f_ta: a[8],
            skirt_f_bt: a[9],
            skirt_f_ba: a[10],
            skirt_friction: a[11],
            ring_friction: a[12],
            be_fx: a[13],
            be_fy: a[14],
            be_torque: a[15],
        }
    }
}

/// The inputs over a macro step: value and up to three time derivatives per
/// input, evaluated as a Taylor polynomial (as `fmi2SetRealInputDerivatives` defines).
#[derive(Copy, Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct LoadPath {
    pub value: [f64; N_LOADS],
    pub derivatives: [[f64; 3]; N_LOADS],
}

impl LoadPath {
    /// Constant inputs.
    pub fn held(l: &[f64; N_LOADS]) -> LoadPath {
        LoadPath { value: *l, derivatives: [[0.0; 3]; N_LOADS] }
    }
    /// The inputs `tau` after the step start.
    pub fn at(&self, tau: f64) -> Loads {
        Loads::from_array(&self.array_at(tau))
    }
    /// [`LoadPath::at`] as the input array (in [`Loads::from_array`] order).
    pub fn array_at(&self, tau: f64) -> [f64; N_LOADS] {
        let mut a = [0.0; N_LOADS];
        for i in 0..N_LOADS {
            let d = &self.derivatives[i];
            a[i] = self.value[i] + tau * (d[0] + tau / 2.0 * (d[1] + tau / 3.0 * d[2]));
        }
        a
    }
}

/// A linear force law on two kinematic quantities `x = (x_a, x_b)` (e.g. a
/// journal centre's X and Y, or the two skirt edges' lateral displacements):
/// `F = K (x - x_ref) + C (x' - v_ref)` added to the incoming force. `K` and
/// `C` are `dF/dx` and `dF/dx'` (a restoring spring has negative `K`).
#[derive(Copy, Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Linear2 {
    pub k: [[f64; 2]; 2],
    pub c: [[f64; 2]; 2],
    pub x_ref: [f64; 2],
    pub v_ref: [f64; 2],
}

impl Linear2 {
    /// An isotropic spring-damper to the origin: `F = -k x - c x'`.
    pub fn spring(k: f64, c: f64) -> Linear2 {
        Linear2 { k: [[-k, 0.0], [0.0, -k]], c: [[-c, 0.0], [0.0, -c]], x_ref: [0.0; 2], v_ref: [0.0; 2] }
    }
    pub(crate) fn force<const K: usize>(&self, x: [&JetK<K>; 2]) -> [f64; 2] {
        let dx = [x[0].v - self.x_ref[0], x[1].v - self.x_ref[1]];
        let dv = [x[0].d - self.v_ref[0], x[1].d - self.v_ref[1]];
        [0, 1].map(|i| self.k[i][0] * dx[0] + self.k[i][1] * dx[1] + self.c[i][0] * dv[0] + self.c[i][1] * dv[1])
    }
}

/// Linearised coupling forces at the four interfaces, all optional.
/// `mb[i]` acts on journal `i` (X, Y); `skirt` gives the net lateral forces
/// at the top and bottom skirt edges against `(e_top, e_bot)`.
#[derive(Copy, Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Linearisation {
    pub mb: [Option<Linear2>; 2],
    pub skirt: Option<Linear2>,
    /// On the big-end force (rod frame) against the rod-frame eccentricity
    /// [`Kinematics::big_end`] (floating big end only).
    pub be: Option<Linear2>,
}

/// Everything about the bodies at one state.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// Journal centres `[mb1, mb2]`, each `[x, y]`.
    pub journal: [[Jet; 2]; 2],
    /// Crank body angular velocity components in the body frame.
    pub crank_w: [Rate; 3],
    pub crank_pin: [Jet; 2],
    /// Piston pin `[x, y]` (global).
    pub pin: [Jet; 2],
    pub e_top: Jet,
    pub e_bot: Jet,
    pub tilt: Jet,
    /// Connecting-rod angle about +Z (of the rod's mean-axis frame when elastic).
    pub conrod_angle: Jet,
    pub flywheel: [Jet; 3],
    pub crankshaft_com: [Jet; 3],
    pub conrod_com: [Jet; 2],
    pub piston_com: [Jet; 2],
    /// Flywheel spin rate about the body axis, `w3 + twist'` (`= w3` when rigid).
    pub flywheel_w3: Rate,
    /// Flywheel twist against the throw (coordinate [`ET`]).
    pub twist: Jet,
    /// Bending coordinates [`B1`], [`B2`] (crank-pin deflections, m).
    pub bending: [Jet; 2],
    /// Connecting-rod bending coordinate [`RB`] (mid-span deflection, m).
    pub conrod_bending: Jet,
    /// Big-end eye centre `E = B - e` (global `[x, y]`; `= crank_pin` with the ideal big end).
    pub big_end_eye: [Jet; 2],
    /// Crank-pin centre relative to the big-end eye, in the rod frame (`x` transverse
    /// in the swing plane, `y` along the rod towards the small end): the big-end
    /// bearing's journal position; its rates `.d` are the rates of the rod-frame
    /// components (the velocity seen from the rotating bush).
    pub big_end: [Jet; 2],
    /// Angular velocity of the crank pin relative to the rod, `w3 - phi'` (the big-end
    /// bearing's `omega` in the bush frame).
    pub big_end_omega: Rate,
    /// Length of the chord between the (deflected) rod end centres, `L_c` (`= L` rigid).
    pub conrod_chord: f64,
}

/// The rotation matrix `R = Ry(b) Rx(a) Rz(th)` as jets, from the sines and cosines.
pub(crate) fn rotation<const K: usize>(th: (JetK<K>, JetK<K>), a: (JetK<K>, JetK<K>), b: (JetK<K>, JetK<K>)) -> [[JetK<K>; 3]; 3] {
    let (st, ct) = th;
    let (sa, ca) = a;
    let (sb, cb) = b;
    let sbsa = sb * sa;
    let cbsa = cb * sa;
    [
        [cb * ct + sbsa * st, sbsa * ct - cb * st, sb * ca],
        [ca * st, ca * ct, -sa],
        [cbsa * st - sb * ct, sb * st + cbsa * ct, cb * ca],
    ]
}

/// `R rho` for a constant body vector `rho` (zero components skipped).
pub(crate) fn rotate<const K: usize>(r: &[[JetK<K>; 3]; 3], rho: [f64; 3]) -> [JetK<K>; 3] {
    [0, 1, 2].map(|i| {
        let mut acc = JetK::<K>::c(0.0);
        for k in 0..3 {
            if rho[k] != 0.0 {
                acc = acc + r[i][k].scale(rho[k]);
            }
        }
        acc
    })
}

/// `R rho` for a body vector `rho` given as jets (components flagged `false` in
/// `nonzero` are the constant 0 and skipped).
fn rotate_jets(r: &[[Jet; 3]; 3], rho: &[Jet; 3], nonzero: [bool; 3]) -> [Jet; 3] {
    [0, 1, 2].map(|i| {
        let mut acc = Jet::c(0.0);
        for k in 0..3 {
            if nonzero[k] {
                acc = acc + r[i][k] * rho[k];
            }
        }
        acc
    })
}

/// The rigid connecting rod from its big-end eye centre `E` to the piston pin, the pin
/// `dx` to the side of `E` (`P_x - E_x`): the exact closure `P_y = E_y + rise`,
/// `rise = sqrt(L^2 - dx^2)`, the rod angle `phi = atan2(-dx, rise)` about +Z and the
/// centre of mass `a` from the eye on the line `E P` (docs/model.md sections 4.1, 4.7).
/// The one closure of the rigid rod: the single-cylinder model and every cylinder of the
/// inline engine (`super::inline`) use it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RigidRod<const K: usize> {
    pub rise: JetK<K>,
    pub angle: JetK<K>,
    pub com: [JetK<K>; 2],
}

/// [`RigidRod`] of length `l`, centre of mass `a` from the eye `eye`; `None` if the rod
/// cannot reach the pin (`|dx|` within `1e-3 L` of `L` or beyond).
pub(crate) fn rigid_rod<const K: usize>(eye: [JetK<K>; 2], dx: JetK<K>, l: f64, a: f64) -> Option<RigidRod<K>> {
    let s2 = JetK::<K>::c(l * l) - dx * dx;
    if !(s2.v > 1e-6 * l * l) {
        return None;
    }
    let rise = s2.sqrt();
    let k = a / l;
    Some(RigidRod { rise, angle: (-dx).atan2(rise), com: [eye[0] + dx.scale(k), eye[1] + rise.scale(k)] })
}

/// The floating big end's eye centre `E = B - e`: `e` the crank-pin centre `B` relative
/// to the eye, global X/Y (coordinates [`BX`], [`BY`]; docs/model.md section 4.7).
pub(crate) fn big_end_eye<const K: usize>(crank_pin: [JetK<K>; 2], e: [JetK<K>; 2]) -> [JetK<K>; 2] {
    [crank_pin[0] - e[0], crank_pin[1] - e[1]]
}

/// The big-end bearing's journal position: the global eccentricity `e` in the rod frame
/// of angle `phi` (`x` transverse, `y` along the rod towards the small end),
/// `R(-phi) e = (e_x cos phi + e_y sin phi, e_y cos phi - e_x sin phi)`; its rates are
/// those seen from the turning bush (docs/model.md section 4.7).
pub(crate) fn in_rod_frame<const K: usize>(e: [JetK<K>; 2], phi: JetK<K>) -> [JetK<K>; 2] {
    let (sphi, cphi) = (phi.sin(), phi.cos());
    [e[0] * cphi + e[1] * sphi, e[1] * cphi - e[0] * sphi]
}

/// The kinematic map at `(q, v)`; fails only if the mechanism cannot close
/// (`|P_x - B_x| >= L`).
pub fn kinematics(p: &Params, q: &Vec7, v: &Vec7) -> Result<Kinematics, String> {
    let c = |k: usize| Jet::coord(k, q[k], v[k]);
    let th = c(TH);
    let (al, be) = (c(AX), c(AY));
    let (x0, y0) = (c(X0), c(Y0));
    let sct = (th.sin(), th.cos());
    let sca = (al.sin(), al.cos());
    let scb = (be.sin(), be.cos());
    let rot = rotation(sct, sca, scb);
    let point = |rho: [f64; 3]| {
        let r = rotate(&rot, rho);
        [x0 + r[0], y0 + r[1], r[2]]
    };
    let bending = [c(B1), c(B2)];
    let (j1, j2, cp) = if p.bending_active() {
        // interface points of the elastic crankshaft: O + R (rho_0 + sum_i u_i b_i)
        let modes = &CRANK_BENDING_MODES;
        let elastic = |rho0: [f64; 3], shape: fn(&BendingMode) -> [f64; 3]| {
            let u = [shape(&modes[0]), shape(&modes[1])];
            let nonzero = [0, 1, 2].map(|k| rho0[k] != 0.0 || u[0][k] != 0.0 || u[1][k] != 0.0);
            let rho = [0, 1, 2].map(|k| {
                let mut x = Jet::c(rho0[k]);
                for i in 0..2 {
                    if u[i][k] != 0.0 {
                        x = x + bending[i].scale(u[i][k]);
                    }
                }
                x
            });
            let r = rotate_jets(&rot, &rho, nonzero);
            [x0 + r[0], y0 + r[1], r[2]]
        };
        (
            elastic([0.0, 0.0, p.mb1_z], |m| m.main_front),
            elastic([0.0, 0.0, p.mb2_z], |m| m.main_rear),
            elastic([0.0, p.crank_radius, 0.0], |m| m.crank_pin),
        )
    } else {
        (point([0.0, 0.0, p.mb1_z]), point([0.0, 0.0, p.mb2_z]), point([0.0, p.crank_radius, 0.0]))
    };
    let fly = point([0.0, 0.0, p.flywheel_z]);
    let cs = point(p.crankshaft_com);
    // body-frame angular velocity of the crank body
    let (ad, bd) = (Rate::coord(AX, v[AX]), Rate::coord(AY, v[AY]));
    let w1 = ad.times(sct.1) + bd.times(sca.1 * sct.0);
    let w2 = bd.times(sca.1 * sct.1) - ad.times(sct.0);
    let w3 = Rate::coord(TH, v[TH]) - bd.times(sca.0);
    let flywheel_w3 = w3 + Rate::coord(ET, v[ET]);
    // big-end eye centre: the crank pin with the ideal big end, E = B - e floating
    let ecc = [c(BX), c(BY)];
    let eye = if p.ideal_big_end { [cp[0], cp[1]] } else { big_end_eye([cp[0], cp[1]], ecc) };
    // conrod loop closure (from the big-end eye)
    let l = p.conrod_length;
    let px = c(XP) + Jet::c(-p.crank_offset);
    let dx = px - eye[0];
    let rod_c = c(RB);
    let (sy, rod_com, phi, chord) = if p.conrod_bending_active() {
        // elastic rod in its mean-axis frame: the chord between the deflected end
        // centres, d_r = (c du_x, L + c du_y) in the rod frame, closes the loop exactly
        let m = &CONROD_BENDING_MODE;
        let chord_x = rod_c.scale(m.small_end[0] - m.big_end[0]);
        let chord_y = Jet::c(l) + rod_c.scale(m.small_end[1] - m.big_end[1]);
        let lc2 = chord_x * chord_x + chord_y * chord_y;
        let s2 = lc2 - dx * dx;
        if !(s2.v > 1e-6 * lc2.v) {
            return Err(format!("the connecting rod cannot reach the pin (lateral distance {:.6e} m >= L)", dx.v));
        }
        let sy = s2.sqrt();
        // rod-frame angle = chord angle - chord angle in the rod frame
        let psi = (-chord_x).atan2(chord_y);
        let phi = (-dx).atan2(sy) - psi;
        let (sp, cph) = (phi.sin(), phi.cos());
        // centre of mass relative to the deflected big end, rod frame: (0, a) - c u_B
        let ax = rod_c.scale(-m.big_end[0]);
        let ay = Jet::c(p.conrod_com_from_big_end) - rod_c.scale(m.big_end[1]);
        let com = [eye[0] + ax * cph - ay * sp, eye[1] + ax * sp + ay * cph];
        (sy, com, phi, lc2.v.sqrt())
    } else {
        let rod = rigid_rod(eye, dx, l, p.conrod_com_from_big_end).ok_or_else(|| format!("the connecting rod cannot reach the pin (lateral distance {:.6e} m >= L)", dx.v))?;
        (rod.rise, rod.com, rod.angle, l)
    };
    let py = eye[1] + sy;
    // the pin relative to the eye in the rod frame (x = (cos phi, sin phi), y = (-sin phi, cos phi))
    let big_end = if p.ideal_big_end { [Jet::c(0.0), Jet::c(0.0)] } else { in_rod_frame(ecc, phi) };
    let big_end_omega = w3 - Rate::of(phi);
    // piston
    let g = c(GP);
    let (sg, cg) = (g.sin(), g.cos());
    let pc = [px - sg.scale(p.piston_com_above_pin), py + cg.scale(p.piston_com_above_pin)];
    let e_top = c(XP) - sg.scale(p.skirt_top_above_pin);
    let e_bot = c(XP) + sg.scale(p.skirt_bottom_below_pin);
    Ok(Kinematics {
        journal: [[j1[0], j1[1]], [j2[0], j2[1]]],
        crank_w: [w1, w2, w3],
        crank_pin: [cp[0], cp[1]],
        pin: [px, py],
        e_top,
        e_bot,
        tilt: g,
        conrod_angle: phi,
        flywheel: fly,
        crankshaft_com: cs,
        conrod_com: rod_com,
        piston_com: pc,
        flywheel_w3,
        twist: c(ET),
        bending,
        conrod_bending: rod_c,
        conrod_chord: chord,
        big_end_eye: eye,
        big_end,
        big_end_omega,
    })
}

/// The full (all `N` coordinates) equations of motion at one state.
#[derive(Clone, Debug)]
pub struct Assembled {
    pub m: Mat,
    /// Velocity (Coriolis, centrifugal, gyroscopic) terms `h`.
    pub h: Vec7,
    /// Generalised applied forces `Q`.
    pub q: Vec7,
    /// Newton stiffness `-dQ/dq` from the linear force elements.
    pub k: Mat,
    /// Newton damping `-dQ/dv` from the linear force elements and the load law.
    pub c: Mat,
    /// Resisting load torque applied.
    pub load_torque: f64,
    /// Journal forces from the linear elements (springs + linearisation), `[mb1, mb2]` x `[x, y]`.
    pub journal_linear: [[f64; 2]; 2],
    /// Net lateral forces at the skirt edges from inputs and linear elements `[top, bottom]`, +X.
    pub skirt_lateral: [f64; 2],
    /// Big-end force on the crank pin from the inputs and the linearisation, rod frame `[x, y]`.
    pub big_end_force: [f64; 2],
    /// Power of the non-conservative forces `F . v` by group ([`W_GAS`] ..), W; the
    /// conservative ones (gravity, springs, modal stiffness) are in [`potential_energy`],
    /// the drive torque ([`W_DRIVE`]) needs the reactions and is left 0 here.
    pub power: [f64; N_WORK],
}

/// `m += s a b^T` on the leading `H x H` block (the entries beyond it are left alone).
fn add_outer<const H: usize>(m: &mut Mat, s: f64, a: &[f64; N], b: &[f64; N]) {
    for i in 0..H {
        if a[i] == 0.0 {
            continue;
        }
        for j in 0..H {
            m[i][j] += s * a[i] * b[j];
        }
    }
}
/// `x += s a` on the leading `H` entries.
fn add_vec<const H: usize>(x: &mut Vec7, s: f64, a: &[f64; N]) {
    for i in 0..H {
        x[i] += s * a[i];
    }
}

/// Apply a linear element to two jets: adds its force to `q` and its
/// stiffness and damping to the Newton matrices; returns the force.
fn apply_linear<const H: usize>(e: &Linear2, x: [&Jet; 2], out: &mut Assembled, jac: bool) -> [f64; 2] {
    let f = e.force(x);
    for a in 0..2 {
        add_vec::<H>(&mut out.q, f[a], &x[a].g);
        if !jac {
            continue;
        }
        for b in 0..2 {
            add_outer::<H>(&mut out.k, -e.k[a][b], &x[a].g, &x[b].g);
            add_outer::<H>(&mut out.c, -e.c[a][b], &x[a].g, &x[b].g);
        }
    }
    f
}

/// Assemble `M`, `h`, `Q` and the Newton matrices at a state with given loads.
pub fn assemble(p: &Params, kin: &Kinematics, v: &Vec7, loads: &Loads, lin: &Linearisation) -> Assembled {
    assemble_with(p, kin, v, loads, lin, true)
}

/// [`assemble`], with the Newton matrices `k`, `c` only when `jac` (else zero).
pub fn assemble_with(p: &Params, kin: &Kinematics, v: &Vec7, loads: &Loads, lin: &Linearisation, jac: bool) -> Assembled {
    assemble_block::<N>(p, kin, v, loads, lin, jac)
}

/// [`assemble_with`] on the leading [`Params::active_len`] coordinates only: the rows
/// and columns of `M`, `k`, `c` and the entries of `h`, `Q` beyond them are left 0.
/// Those coordinates are all locked (at rest), and every entry inside the block is
/// computed by the same operations in the same order as the full assembly, so it is
/// bit-identical to it (the rigid E6 model on floating bearings: 7 of the 13
/// coordinates, in a block of 8: a third of the outer-product work).
pub fn assemble_active(p: &Params, kin: &Kinematics, v: &Vec7, loads: &Loads, lin: &Linearisation, jac: bool) -> Assembled {
    match p.active_len() {
        // 8 rather than 7: the row loops then run in whole pairs (the eighth coordinate,
        // the flywheel twist, is locked at rest in the rigid model: its entries are 0)
        0..=8 => assemble_block::<8>(p, kin, v, loads, lin, jac),
        9..=11 => assemble_block::<11>(p, kin, v, loads, lin, jac),
        _ => assemble_block::<N>(p, kin, v, loads, lin, jac),
    }
}

/// The assembly on the leading `H` coordinates (`H >= p.active_len()`).
fn assemble_block<const H: usize>(p: &Params, kin: &Kinematics, v: &Vec7, loads: &Loads, lin: &Linearisation, jac: bool) -> Assembled {
    let mut out = Assembled {
        m: [[0.0; N]; N],
        h: [0.0; N],
        q: [0.0; N],
        k: [[0.0; N]; N],
        c: [[0.0; N]; N],
        load_torque: 0.0,
        journal_linear: [[0.0; 2]; 2],
        skirt_lateral: [0.0; 2],
        big_end_force: [0.0; 2],
        power: [0.0; N_WORK],
    };
    // translational inertia and gravity
    let g = p.gravity;
    let trans = |m: f64, comps: &[Jet], out: &mut Assembled| {
        for (i, c) in comps.iter().enumerate() {
            add_outer::<H>(&mut out.m, m, &c.g, &c.g);
            add_vec::<H>(&mut out.h, m * c.dd, &c.g);
            if i == 1 {
                add_vec::<H>(&mut out.q, -m * g, &c.g);
            }
        }
    };
    trans(p.crankshaft_mass, &kin.crankshaft_com, &mut out);
    trans(p.flywheel_mass, &kin.flywheel, &mut out);
    trans(p.conrod_mass, &kin.conrod_com, &mut out);
    trans(p.piston_mass, &kin.piston_com, &mut out);
    // crank body rotation (both parts share the body frame; inertias add)
    if !p.flexible {
        let ib = [0, 1, 2].map(|i| p.crankshaft_inertia[i] + p.flywheel_inertia[i]);
        let w = kin.crank_w.map(|r| r.w);
        let iw = [ib[0] * w[0], ib[1] * w[1], ib[2] * w[2]];
        let gyro = [w[1] * iw[2] - w[2] * iw[1], w[2] * iw[0] - w[0] * iw[2], w[0] * iw[1] - w[1] * iw[0]];
        for i in 0..3 {
            let r = &kin.crank_w[i];
            add_outer::<H>(&mut out.m, ib[i], &r.g, &r.g);
            add_vec::<H>(&mut out.h, ib[i] * r.bias + gyro[i], &r.g);
        }
    } else {
        // crankshaft with the crank-body rates; the axisymmetric flywheel spins at
        // w3 + twist' in the same (crank-body) frame: Euler's equations in a frame
        // rotating at Omega = w_c with constant inertia: I w' + Omega x I w
        let omega = kin.crank_w.map(|r| r.w);
        let fly = [kin.crank_w[0], kin.crank_w[1], kin.flywheel_w3];
        for (inertia, rates) in [(p.crankshaft_inertia, &kin.crank_w), (p.flywheel_inertia, &fly)] {
            let w = rates.map(|r| r.w);
            let iw = [inertia[0] * w[0], inertia[1] * w[1], inertia[2] * w[2]];
            let gyro = [omega[1] * iw[2] - omega[2] * iw[1], omega[2] * iw[0] - omega[0] * iw[2], omega[0] * iw[1] - omega[1] * iw[0]];
            for i in 0..3 {
                let r = &rates[i];
                add_outer::<H>(&mut out.m, inertia[i], &r.g, &r.g);
                add_vec::<H>(&mut out.h, inertia[i] * r.bias + gyro[i], &r.g);
            }
        }
        // torsional spring-damper between throw and flywheel
        let (kt, ct) = (p.torsion_stiffness, p.torsion_damping());
        out.q[ET] -= kt * kin.twist.v + ct * kin.twist.d;
        out.power[W_DAMPING] -= ct * kin.twist.d * kin.twist.d;
        if jac {
            out.k[ET][ET] += kt;
            out.c[ET][ET] += ct;
        }
    }
    if p.bending_active() {
        // crankshaft bending modes in the mean-axis frame: modal mass, stiffness and
        // damping; the coupling to the rest is through the interface points above
        for i in 0..2 {
            add_modal::<H>(&mut out, B1 + i, CRANK_BENDING_MODES[i].modal_mass, p.bending_stiffness_damping(i), &kin.bending[i], jac);
        }
        // Coriolis coupling of the modes in the spinning body frame (first order in b;
        // its counterpart in the rotation equation is second order and dropped)
        let g = BENDING_GYROSCOPIC * kin.crank_w[2].w;
        out.q[B1] -= g * kin.bending[1].d;
        out.q[B2] += g * kin.bending[0].d;
        if jac {
            out.c[B1][B2] += g;
            out.c[B2][B1] -= g;
        }
    }
    if p.conrod_bending_active() {
        // connecting-rod bending mode in its mean-axis frame: modal mass, stiffness and
        // damping; the coupling is through the loop closure (rod frame and centre of mass)
        add_modal::<H>(&mut out, RB, CONROD_BENDING_MODE.modal_mass, p.conrod_stiffness_damping(), &kin.conrod_bending, jac);
    }
    // planar rotations of conrod and piston
    for (inertia, a) in [(p.conrod_inertia, &kin.conrod_angle), (p.piston_inertia, &kin.tilt)] {
        add_outer::<H>(&mut out.m, inertia, &a.g, &a.g);
        add_vec::<H>(&mut out.h, inertia * a.dd, &a.g);
    }
    // piston axial forces at the pin
    let fy = -loads.f_gas + loads.skirt_friction + loads.ring_friction;
    add_vec::<H>(&mut out.q, fy, &kin.pin[1].g);
    let pin_v = kin.pin[1].d;
    out.power[W_GAS] = -loads.f_gas * pin_v;
    out.power[W_RING] = loads.ring_friction * pin_v;
    out.power[W_SKIRT] = loads.skirt_friction * pin_v;
    // skirt normal forces at the edges (+X pushes towards the major thrust side)
    let mut lat = [loads.skirt_f_ta - loads.skirt_f_tt, loads.skirt_f_ba - loads.skirt_f_bt];
    add_vec::<H>(&mut out.q, lat[0], &kin.e_top.g);
    add_vec::<H>(&mut out.q, lat[1], &kin.e_bot.g);
    out.power[W_SKIRT] += lat[0] * kin.e_top.d + lat[1] * kin.e_bot.d;
    let edges = [&kin.e_top, &kin.e_bot];
    if p.guide_stiffness > 0.0 || p.guide_damping > 0.0 {
        let f = apply_linear::<H>(&Linear2::spring(p.guide_stiffness, p.guide_damping), edges, &mut out, jac);
        lat[0] += f[0];
        lat[1] += f[1];
        // the spring part is potential energy; the damper dissipates
        out.power[W_DAMPING] -= p.guide_damping * (kin.e_top.d * kin.e_top.d + kin.e_bot.d * kin.e_bot.d);
    }
    if let Some(e) = &lin.skirt {
        let f = apply_linear::<H>(e, edges, &mut out, jac);
        lat[0] += f[0];
        lat[1] += f[1];
        out.power[W_SKIRT] += f[0] * kin.e_top.d + f[1] * kin.e_bot.d;
    }
    out.skirt_lateral = lat;
    // bearings
    let fin = [[loads.mb1_fx, loads.mb1_fy], [loads.mb2_fx, loads.mb2_fy]];
    for b in 0..2 {
        let jx = [&kin.journal[b][0], &kin.journal[b][1]];
        add_vec::<H>(&mut out.q, fin[b][0], &jx[0].g);
        add_vec::<H>(&mut out.q, fin[b][1], &jx[1].g);
        out.power[W_MB1 + b] += fin[b][0] * jx[0].d + fin[b][1] * jx[1].d;
        if p.support_stiffness > 0.0 || p.support_damping > 0.0 {
            let f = apply_linear::<H>(&Linear2::spring(p.support_stiffness, p.support_damping), jx, &mut out, jac);
            out.journal_linear[b][0] += f[0];
            out.journal_linear[b][1] += f[1];
            out.power[W_DAMPING] -= p.support_damping * (jx[0].d * jx[0].d + jx[1].d * jx[1].d);
        }
        if let Some(e) = &lin.mb[b] {
            let f = apply_linear::<H>(e, jx, &mut out, jac);
            out.journal_linear[b][0] += f[0];
            out.journal_linear[b][1] += f[1];
            out.power[W_MB1 + b] += f[0] * jx[0].d + f[1] * jx[1].d;
        }
    }
    // floating big end: the film force on the pin relative to the eye (rod frame) works
    // through the rod-frame eccentricity, the torque through the relative rotation
    // w3 - phi' (pin + T, rod - T - (e x F)_z: docs/model.md section 4.7)
    if !p.ideal_big_end {
        let e = [&kin.big_end[0], &kin.big_end[1]];
        let mut f = [loads.be_fx, loads.be_fy];
        add_vec::<H>(&mut out.q, f[0], &e[0].g);
        add_vec::<H>(&mut out.q, f[1], &e[1].g);
        if let Some(lb) = &lin.be {
            let fl = apply_linear::<H>(lb, e, &mut out, jac);
            f[0] += fl[0];
            f[1] += fl[1];
        }
        out.big_end_force = f;
        let rel = &kin.big_end_omega;
        add_vec::<H>(&mut out.q, loads.be_torque, &rel.g);
        out.power[W_BE] = f[0] * e[0].d + f[1] * e[1].d + loads.be_torque * rel.w;
    }
    // torques about the body axis
    let axis = &kin.crank_w[2];
    out.power[W_MB1] += loads.mb1_torque * axis.w;
    out.power[W_MB2] += loads.mb2_torque * axis.w;
    if !p.flexible {
        let (tl, dtl) = p.load.eval(v[TH]);
        out.load_torque = tl;
        add_vec::<H>(&mut out.q, loads.mb1_torque + loads.mb2_torque - tl, &axis.g);
        out.power[W_LOAD] = -tl * axis.w;
        if jac {
            let mut e_th = [0.0; N];
            e_th[TH] = 1.0;
            add_outer::<H>(&mut out.c, dtl, &axis.g, &e_th);
        }
    } else {
        // bearing torques on the crankshaft, the load (dynamometer) on the flywheel,
        // as a function of the flywheel speed theta' + twist'
        let (tl, dtl) = p.load.eval(v[TH] + v[ET]);
        out.load_torque = tl;
        add_vec::<H>(&mut out.q, loads.mb1_torque + loads.mb2_torque, &axis.g);
        add_vec::<H>(&mut out.q, -tl, &kin.flywheel_w3.g);
        out.power[W_LOAD] = -tl * kin.flywheel_w3.w;
        if jac {
            let mut e_w = [0.0; N];
            e_w[TH] = 1.0;
            e_w[ET] = 1.0;
            add_outer::<H>(&mut out.c, dtl, &kin.flywheel_w3.g, &e_w);
        }
    }
    out
}

/// Modal stiffness `m (2 pi f)^2` and damping `2 zeta m 2 pi f` of a mode of
/// modal mass `m` and frequency `f` Hz.
fn modal_stiffness_damping(modal_mass: f64, frequency_hz: f64, zeta: f64) -> (f64, f64) {
    let w = 2.0 * std::f64::consts::PI * frequency_hz;
    (modal_mass * w * w, 2.0 * zeta * modal_mass * w)
}

/// One modal coordinate `coord` (jet `b`): modal mass, spring-damper `(k, c)`,
/// and with `jac` its Newton matrices.
fn add_modal<const H: usize>(out: &mut Assembled, coord: usize, modal_mass: f64, (k, c): (f64, f64), b: &Jet, jac: bool) {
    add_outer::<H>(&mut out.m, modal_mass, &b.g, &b.g);
    out.q[coord] -= k * b.v + c * b.d;
    out.power[W_DAMPING] -= c * b.d * b.d;
    if jac {
        out.k[coord][coord] += k;
        out.c[coord][coord] += c;
    }
}

/// Kinetic energy `1/2 v^T M v`.
pub fn kinetic_energy(a: &Assembled, v: &Vec7) -> f64 {
    let mut t = 0.0;
    for i in 0..N {
        for j in 0..N {
            t += 0.5 * v[i] * a.m[i][j] * v[j];
        }
    }
    t
}

/// Potential energy of every conservative force: gravity (zero at y = 0), the test-mode
/// springs, the torsion spring and the modal strain energy of the bending modes.
pub fn potential_energy(p: &Params, kin: &Kinematics) -> f64 {
    let mut u = p.gravity
        * (p.crankshaft_mass * kin.crankshaft_com[1].v
            + p.flywheel_mass * kin.flywheel[1].v
            + p.conrod_mass * kin.conrod_com[1].v
            + p.piston_mass * kin.piston_com[1].v);
    for j in &kin.journal {
        u += 0.5 * p.support_stiffness * (j[0].v * j[0].v + j[1].v * j[1].v);
    }
    u += 0.5 * p.guide_stiffness * (kin.e_top.v.powi(2) + kin.e_bot.v.powi(2));
    if p.flexible {
        u += 0.5 * p.torsion_stiffness * kin.twist.v * kin.twist.v;
    }
    if p.bending_active() {
        for i in 0..2 {
            u += 0.5 * p.bending_stiffness_damping(i).0 * kin.bending[i].v * kin.bending[i].v;
        }
    }
    if p.conrod_bending_active() {
        u += 0.5 * p.conrod_stiffness_damping().0 * kin.conrod_bending.v * kin.conrod_bending.v;
    }
    u
}

/// Accelerations of all coordinates (locked ones have zero acceleration:
/// the prescriptions are constant speed or rest) and the reactions
/// `r = M a + h - Q` (zero on free rows, constraint forces on locked rows).
pub fn solve_accelerations(free: &[bool; N], a: &Assembled) -> Result<(Vec7, Vec7), String> {
    let mut idx_buf = [0usize; N];
    let mut n = 0;
    for i in 0..N {
        if free[i] {
            idx_buf[n] = i;
            n += 1;
        }
    }
    let idx = &idx_buf[..n];
    let mut acc = [0.0; N];
    if n > 0 {
        let mut m = [[0.0; N]; N];
        let mut f = [0.0; N];
        for (r, &i) in idx.iter().enumerate() {
            f[r] = a.q[i] - a.h[i];
            for (c, &j) in idx.iter().enumerate() {
                m[r][c] = a.m[i][j];
            }
        }
        let lu = Lu::factor(&m, n).map_err(|_| "singular mass matrix".to_string())?;
        let x = lu.solve(&f);
        for (r, &i) in idx.iter().enumerate() {
            acc[i] = x[r];
        }
    }
    let mut res = [0.0; N];
    for i in 0..N {
        let mut s = a.h[i] - a.q[i];
        for j in 0..N {
            s += a.m[i][j] * acc[j];
        }
        res[i] = if free[i] { 0.0 } else { s };
    }
    Ok((acc, res))
}

/// Second time derivative of a jet given the accelerations.
pub fn accel_of(j: &Jet, acc: &Vec7) -> f64 {
    j.dd + (0..N).map(|k| j.g[k] * acc[k]).sum::<f64>()
}

/// Forces recovered from the solved motion (Newton-Euler on the piston and the rod).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Reactions {
    /// Force of the rod on the piston at the pin, `[x, y]`.
    pub pin: [f64; 2],
    /// Force of the rod on the crank pin, `[x, y]`.
    pub crank_pin: [f64; 2],
    /// Total lateral force of the liner on the piston (skirt forces, or the ideal guide).
    pub side_force: f64,
    /// Torque the speed control applies about the crank axis (prescribed speed only).
    pub drive_torque: f64,
    /// Total support force on each journal `[mb1, mb2]` x `[x, y]`: inputs,
    /// linear elements and, with ideal bearings, the constraint reaction.
    pub journal: [[f64; 2]; 2],
}

/// Recover pin, crank-pin and support forces from the state and accelerations.
pub fn reactions(p: &Params, kin: &Kinematics, asm: &Assembled, loads: &Loads, acc: &Vec7, res: &Vec7) -> Reactions {
    let g = p.gravity;
    let a_pc = [accel_of(&kin.piston_com[0], acc), accel_of(&kin.piston_com[1], acc)];
    let a_rc = [accel_of(&kin.conrod_com[0], acc), accel_of(&kin.conrod_com[1], acc)];
    let phi_dd = accel_of(&kin.conrod_angle, acc);
    let f_app_y = -loads.f_gas + loads.skirt_friction + loads.ring_friction - p.piston_mass * g;
    let pin_y = p.piston_mass * a_pc[1] - f_app_y;
    // rod: d x F_P = I phi'' + k m d x (a_c - g_vec) - T_b, F_P = -pin force, moments
    // about the big-end eye E, T_b the big-end bearing's torque on the rod
    let eye = [kin.big_end_eye[0].v, kin.big_end_eye[1].v];
    let d = [kin.pin[0].v - eye[0], kin.pin[1].v - eye[1]];
    let rel = [a_rc[0], a_rc[1] + g];
    let mz = if p.conrod_bending_active() {
        // elastic rod: Newton-Euler of its mean-axis frame (the momenta of deformation
        // vanish), centre of mass at r_c from the crank pin, frame angle phi
        let rc = [kin.conrod_com[0].v - eye[0], kin.conrod_com[1].v - eye[1]];
        p.conrod_inertia * phi_dd + p.conrod_mass * (rc[0] * rel[1] - rc[1] * rel[0])
    } else {
        let k = p.conrod_com_from_big_end / p.conrod_length;
        p.conrod_inertia * phi_dd + k * p.conrod_mass * (d[0] * rel[1] - d[1] * rel[0])
    };
    let mz = if p.ideal_big_end {
        mz
    } else {
        // T_b = -T - (e x F)_z with e = B - E and F the film force on the pin, global
        let (s, c) = kin.conrod_angle.v.sin_cos();
        let [fr, fa] = asm.big_end_force;
        let f = [fr * c - fa * s, fr * s + fa * c];
        let e = [kin.crank_pin[0].v - eye[0], kin.crank_pin[1].v - eye[1]];
        mz + loads.be_torque + (e[0] * f[1] - e[1] * f[0])
    };
    let fp_y = -pin_y;
    let fp_x = (d[0] * fp_y - mz) / d[1];
    let pin = [-fp_x, pin_y];
    let side = p.piston_mass * a_pc[0] - pin[0];
    // force of the crank pin on the rod, F_B = m a - F_P - m g_vec; on the crank: -F_B
    let fb = [p.conrod_mass * a_rc[0] - fp_x, p.conrod_mass * (a_rc[1] + g) - fp_y];
    let drive = if p.prescribed_speed { res[TH] } else { 0.0 };
    let mut journal = [
        [loads.mb1_fx + asm.journal_linear[0][0], loads.mb1_fy + asm.journal_linear[0][1]],
        [loads.mb2_fx + asm.journal_linear[1][0], loads.mb2_fy + asm.journal_linear[1][1]],
    ];
    if p.ideal_bearings {
        // res on rows (X0, Y0, AX, AY) = sum_i J_i^T F_i over the two journals
        let rows = [X0, Y0, AX, AY];
        let mut m = [[0.0; N]; N];
        let mut b = [0.0; N];
        for (r, &row) in rows.iter().enumerate() {
            b[r] = res[row];
            for bearing in 0..2 {
                for axis in 0..2 {
                    m[r][2 * bearing + axis] = kin.journal[bearing][axis].g[row];
                }
            }
        }
        if let Ok(lu) = Lu::factor(&m, 4) {
            let f = lu.solve(&b);
            for bearing in 0..2 {
                for axis in 0..2 {
                    journal[bearing][axis] += f[2 * bearing + axis];
                }
            }
        }
    }
    Reactions { pin, crank_pin: [-fb[0], -fb[1]], side_force: side, drive_torque: drive, journal }
}
