//! # e6_data: the one home of the Ricardo E6 engine data
//!
//! Every number of the E6 model lives here, beside its source: a table or
//! section of the thesis (Ricardo E6 single-cylinder engine, chapters 5 and 6)
//! or the word **assumption** with the reason. Units, flexbody and the
//! shipped scenarios take their E6 defaults from these constants; no unit
//! keeps a copy of its own. SI units throughout (the thesis tables are in mm,
//! kg mm^2 and cP; the conversion is done here, once).
//!
//! [`admissibility`] holds the physical bounds inertia data must satisfy, so
//! that an impossible value is refused where it enters (a unit's
//! instantiation), not discovered as a wrong answer.
//!
//! Must never: compute physics, depend on another crate, or hold a number
//! without its source.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod admissibility;
pub mod combustion;

/// Engine geometry and the operating point.
pub mod engine {
    /// Bore, m: 3 in (thesis sec. 5.3, Table 6.1).
    pub const BORE: f64 = 0.0762;
    /// Stroke, m: 4.375 in (thesis sec. 5.3, Table 6.1).
    pub const STROKE: f64 = 0.111125;
    /// Crank radius, m: half the stroke.
    pub const CRANK_RADIUS: f64 = STROKE / 2.0;
    /// Connecting rod length centre to centre, m. **Assumption**: the thesis
    /// does not give it; 241.3 mm (9.5 in) is the value commonly quoted for the E6.
    pub const CONROD_LENGTH: f64 = 0.2413;
    /// Crank offset towards the major thrust side, m: none in the E6 (thesis
    /// sec. 7.3 studies offsets as a design change).
    pub const CRANK_OFFSET: f64 = 0.0;
    /// Compression ratio of the tests (thesis sec. 6.2: 8:1, gasoline, full throttle).
    pub const COMPRESSION_RATIO: f64 = 8.0;
    /// Piston crown area for the gas force, m^2 (thesis sec. 5.5.1). Note: the
    /// bore area is pi/4 B^2 = 4.56e-3 m^2; the thesis applies the gas
    /// pressure to 4.3e-3 m^2, which this model keeps for the gas force.
    pub const CROWN_AREA: f64 = 4.3e-3;
    /// Test speed, rpm (thesis sec. 5.3 and 6.2).
    pub const SPEED_RPM: f64 = 1800.0;
    /// Test speed, rad/s.
    pub const SPEED: f64 = SPEED_RPM * std::f64::consts::PI / 30.0;
    /// Dynamometer (brake) torque at the test speed, N m: the mean torque of
    /// the specification's operating point (35 N m). The thesis (sec. 5.3)
    /// quotes the E6's *maximum* torque as 40 N m at 1800 rpm; the tests run
    /// below it.
    pub const BRAKE_TORQUE: f64 = 35.0;
    /// Crankcase pressure, Pa. **Assumption**: atmospheric (open breather).
    pub const P_CRANKCASE: f64 = 1.01325e5;
    /// Gravitational acceleration along -Y, m/s^2 (standard gravity).
    pub const GRAVITY: f64 = 9.81;
}

/// Masses and inertias of the moving parts (thesis Table 5.2, given there in
/// kg and kg mm^2). Table 5.2 does not say about which point its inertias are
/// taken; each constant says how it is read and why (see [`crate::admissibility`]).
pub mod inertia {
    /// Flywheel mass, kg (Table 5.2).
    pub const FLYWHEEL_MASS: f64 = 85.23;
    /// Flywheel inertias [Ixx, Iyy, Izz] about its centre, kg m^2 (Table 5.2;
    /// a disc: Ixx = Iyy, and Izz < Ixx + Iyy holds). Ixx = Iyy is the diametral
    /// inertia that resists the flywheel's tilt on its overhang (the bending crank's
    /// whirl analysis, `crank_train::physics::crank_beam::FlywheelInertia`), Izz the
    /// polar one of its spin: so the diametral inertia is the thesis's number, not an
    /// assumption. Izz / Ixx = 1.846, not a thin disc's 2: they are to six figures the
    /// inertias of a uniform disc 480 mm across and 120 mm thick with the table's 85.23
    /// kg (`R^2 = 2 Izz / m`, `h^2 = 12 (Ixx - Izz / 2) / m`; test
    /// `flywheel_inertias_are_a_uniform_discs`).
    pub const FLYWHEEL_INERTIA: [f64; 3] = [1.32959, 1.32959, 2.454628];
    /// Piston mass, kg (Table 5.2).
    pub const PISTON_MASS: f64 = 0.45;
    /// Piston inertias [Ix, Iy, Iz], kg m^2 (Table 5.2). The pin axis is Z;
    /// read about the piston's centre of mass (a 76 mm piston of 0.45 kg: the
    /// values are well inside the bounds of a solid of that size).
    pub const PISTON_INERTIA: [f64; 3] = [0.00195, 0.00195, 0.000462];
    /// Connecting rod mass, kg (Table 5.2).
    pub const CONROD_MASS: f64 = 2.01;
    /// Connecting rod inertia about the swing axis (Z) **about the big-end
    /// centre**, kg m^2 (Table 5.2 Iz = 45,745 kg mm^2). Read about the centre
    /// of mass it would exceed m a b <= m L^2 / 4 = 0.029 kg m^2, the most any
    /// 2.01 kg body can have between two pins 241.3 mm apart, so it is the
    /// inertia about the big end (the rod's part frame origin).
    pub const CONROD_IZZ_BIG_END: f64 = 0.045745;
    /// Connecting rod inertia about its long axis, kg m^2 (Table 5.2 Iy = 849 kg mm^2).
    pub const CONROD_IYY: f64 = 0.000849;
    /// Connecting rod centre of mass from the big-end centre along the rod, m.
    /// **Derived**: the thesis gives none; 105.5 mm is the centre of mass of
    /// flexbody's E6 rod beam model (`flexbody::e6::conrod`, shank and end
    /// bosses tuned to Table 5.2's mass and big-end inertia and to the Table
    /// 6.3 first bending mode). With it the inertia about the centre of mass
    /// is [`CONROD_IZZ_BIG_END`] - m d^2 = 0.02337 kg m^2, below m a b = 0.0288.
    pub const CONROD_COM_FROM_BIG_END: f64 = 0.1055;
    /// Connecting rod inertia about Z through its centre of mass, kg m^2:
    /// the parallel-axis transfer of [`CONROD_IZZ_BIG_END`].
    pub const CONROD_IZZ_COM: f64 = CONROD_IZZ_BIG_END - CONROD_MASS * CONROD_COM_FROM_BIG_END * CONROD_COM_FROM_BIG_END;
    /// Crankshaft mass, kg (Table 5.2).
    pub const CRANKSHAFT_MASS: f64 = 14.96;
    /// Crankshaft inertias [Ix, Iy, Iz], kg m^2 (Table 5.2), body frame: Z the
    /// crank axis, Y along the throw. Read, like the rod's, **about the part frame
    /// origin**: on the crank axis in the throw plane (so Iz is the inertia about
    /// the axis; flexbody's beam model was tuned to it as such). One reading for
    /// every Table 5.2 entry: the rod's value is only possible about its frame
    /// origin (the big end), and the flywheel's origin is its centre of mass. The
    /// principal moments about the centre of mass are [`CRANKSHAFT_INERTIA_COM`]
    /// (both sets pass the triangle inequalities). The difference is small (Iz
    /// -2.3 %), but with the offset centre of mass the axis reading keeps the
    /// crankshaft's inertia about its axis at Table 5.2's value.
    pub const CRANKSHAFT_INERTIA: [f64; 3] = [0.246534, 0.236228, 0.030071];
    /// Crankshaft centre of mass in its body frame (x, y along the throw, z along the
    /// axis from the throw plane), m. **Derived**: the thesis gives the crankshaft's
    /// mass and inertias only (Table 5.2) and says (sec. 7.2.1, on the bearing loads of Fig. 7.12)
    /// that the crankshaft adds "almost a constant inertial contribution due to its
    /// rotary motion": its centre of mass is off the axis, on the counterweight side.
    /// Value: the centre of mass of flexbody's E6 crankshaft beam model
    /// (`flexbody::e6::crankshaft(&CrankshaftDims::default())`, consistent mass
    /// matrix, `fe::rigid_properties`): 14.399 kg, first moment -0.097967 kg m
    /// along y, so y = -6.8037 mm (counterweights at -y); checked by flexbody's
    /// tests. Kept as an offset with Table 5.2's 14.96 kg (first moment -0.10178 kg m),
    /// not scaled to the model's first moment (-6.549 mm): the model is 3.7 % light
    /// because its sections were tuned to the Table 6.3 frequencies, with no
    /// information where the missing mass sits; distributing it like the model's own
    /// mass keeps the centre of mass, putting it on the axis would not be neutral.
    ///
    /// z = 0 although the beam model's centre of mass is at z = +9.19 mm (its axis
    /// parts, stubs and flywheel seat, are not symmetric about the throw plane): the
    /// unbalanced parts (webs, counterweights, pin) are symmetric about the throw
    /// plane, so the model's product of inertia I_yz about the origin vanishes and the
    /// centrifugal load of the unbalance acts in the throw plane. A body with diagonal
    /// inertia (the crank train's) carries its centrifugal load at the centre of mass'
    /// z: z = 0 puts it right, and only misplaces the shaft's weight by 9.2 mm (a 9.6 N
    /// shift between the main bearings).
    ///
    /// Hand check (balance): the rotating mass at the crank pin is the rod's big-end
    /// share m_r (1 - a / L) = 2.01 x 0.5628 = 1.131 kg, the reciprocating mass the
    /// piston and the rod's small-end share, 0.45 + 0.879 = 1.329 kg. The crank is
    /// balanced for the rotating mass plus a fraction k of the reciprocating mass when
    /// m_c |y_c| = (m_rot + k m_rec) r: 0.10178 kg m / 0.0555625 m = 1.832 kg, so
    /// k = (1.832 - 1.131) / 1.329 = 0.53, inside the usual 0 to 0.6 of single-cylinder
    /// engines (a rotating-only balance would need y_c = -4.2 mm, 60 % -7.2 mm).
    pub const CRANKSHAFT_COM: [f64; 3] = [0.0, -6.8037e-3, 0.0];
    /// Crankshaft principal moments about its centre of mass in the body frame, kg m^2:
    /// [`CRANKSHAFT_INERTIA`] (about the origin on the axis) transferred by the parallel
    /// axes to [`CRANKSHAFT_COM`], `I_com = I_O - m (|c|^2 - c_k^2)` per axis k. The
    /// product of inertia the transfer creates (m x_c y_c) is zero; Table 5.2 gives no
    /// products, so the body frame is taken as principal.
    pub const CRANKSHAFT_INERTIA_COM: [f64; 3] = {
        let [x, y, z] = CRANKSHAFT_COM;
        let m = CRANKSHAFT_MASS;
        let i = CRANKSHAFT_INERTIA;
        [i[0] - m * (y * y + z * z), i[1] - m * (x * x + z * z), i[2] - m * (x * x + y * y)]
    };
}

/// Positions along the crankshaft and in the piston (thesis Fig. 5.1 shows
/// them; the OCR text lost the dimensions).
pub mod layout {
    /// Front main bearing, z from the throw plane, m. **Assumption**: the
    /// thesis gives no axial positions; a symmetric 140 mm bearing span.
    pub const MB1_Z: f64 = -0.070;
    /// Flywheel-end main bearing, z, m. **Assumption** (see [`MB1_Z`]).
    pub const MB2_Z: f64 = 0.070;
    /// Flywheel centre, z, m. **Assumption**: 110 mm overhang beyond the rear bearing.
    pub const FLYWHEEL_Z: f64 = 0.180;
    /// Piston pin below the crown, m. **Assumption** (typical compression height).
    pub const PIN_BELOW_CROWN: f64 = 0.045;
    /// Skirt top edge above the pin, m. **Assumption**.
    pub const SKIRT_TOP_ABOVE_PIN: f64 = 0.015;
    /// Skirt bottom edge below the pin, m. **Assumption**.
    pub const SKIRT_BOTTOM_BELOW_PIN: f64 = 0.040;
    /// Piston centre of mass above the pin, m. **Assumption**.
    pub const PISTON_COM_ABOVE_PIN: f64 = 0.005;
    /// Top ring below the crown, m. **Assumption**.
    pub const RING_BELOW_CROWN: f64 = 0.008;
}

/// The E6 as an inline multi-cylinder engine (`scenarios/i4_1800rpm.toml`). The
/// thesis engine has one cylinder: every number here is an **assumption** made to
/// build an inline-4 of E6 cylinders, with its reason; the cylinders, bearings and
/// flywheel themselves are the E6's.
pub mod inline {
    /// Distance between neighbouring throws and between neighbouring main bearings, m.
    /// **Assumption**: the E6's bearing span ([`super::layout::MB2_Z`] -
    /// [`super::layout::MB1_Z`]), so that every throw sits between two bearings exactly
    /// as the E6's does (a production inline-4 of 76 mm bore has about 90 mm, but its
    /// bearings and webs are narrower than the E6's).
    pub const THROW_PITCH: f64 = super::layout::MB2_Z - super::layout::MB1_Z;
    /// Throw angles of the flat-plane inline-4, deg: 0-180-180-0, the standard crank of
    /// a four-stroke inline-4 (Heywood, *Internal Combustion Engine Fundamentals*, sec.
    /// 2.2; Taylor, *The Internal-Combustion Engine in Theory and Practice*, vol. 2 ch. 8).
    pub const I4_THROWS_DEG: [f64; 4] = [0.0, 180.0, 180.0, 0.0];
    /// Firing order 1-3-4-2, the usual one of that crank (same sources).
    pub const I4_FIRING_ORDER: [usize; 4] = [1, 3, 4, 2];
    /// Scale of the dynamometer torque against the single cylinder's: four cylinders at
    /// the same operating point deliver four times the brake torque. **Assumption**: the
    /// five main bearings' extra friction (against the E6's two) is left to the load
    /// curve's slope, which absorbs it by a small change of speed.
    pub const I4_LOAD_SCALE: f64 = 4.0;

    /// The crankshaft's torsion across the throws (docs/model.md section 4.9): the
    /// section dimensions of one throw that Carter's equivalent-length formula takes.
    /// The thesis gives the E6 crankshaft's mass, inertia and modes (Tables 5.2, 6.3) but
    /// no drawing; the pin and web dimensions are those of the E6 crankshaft's beam
    /// model (`flexbody::e6::CrankshaftDims`), tuned so that its first two free-free
    /// modes match Table 6.3's FE frequencies within 1.3 % and its mass and polar inertia
    /// Table 5.2's within 4 %.
    pub mod torsion {
        use super::super::{big_end, bearing, flexible};
        /// Shear modulus of the crankshaft steel, Pa: **derived**, `E / (2 (1 + nu))` of
        /// Table 5.3 (205 GPa, 0.29): 79.5 GPa.
        pub const SHEAR_MODULUS: f64 = flexible::STEEL_YOUNGS_MODULUS / (2.0 * (1.0 + flexible::STEEL_POISSON));
        /// Main journal diameter, m: twice the main bearing radius (Table 5.6: 30 mm).
        pub const JOURNAL_DIAMETER: f64 = 2.0 * bearing::RADIUS;
        /// Crank pin diameter, m: twice the big end's radius (an **assumption** there:
        /// 50 mm; the beam model's pin is the same 50 mm).
        pub const PIN_DIAMETER: f64 = 2.0 * big_end::RADIUS;
        /// Crank pin length between the webs, m. **Assumption**: the beam model's 36 mm
        /// (room for the 22 mm big end, [`big_end::LENGTH`], with thrust faces).
        pub const PIN_LENGTH: f64 = 0.036;
        /// Web thickness (axial), m. **Assumption**: the beam model's tuned 26 mm.
        pub const WEB_THICKNESS: f64 = 0.026;
        /// Web width (normal to the throw), m. **Assumption**: the beam model's tuned
        /// 70 mm (wider than the 50 mm pin and the 60 mm journal, as webs are).
        pub const WEB_WIDTH: f64 = 0.070;
        /// Damping ratio of the first torsional mode without damper. **Assumption**: the
        /// thesis's 1 % modal damping of the flexible parts (sec. 3.1,
        /// [`flexible::DAMPING_RATIO`]), for want of a measurement of the E6's torsional
        /// damping: it stands for the steel's hysteresis and the oil films' shear, which a
        /// plain crankshaft without a damper has little else of.
        pub const DAMPING_RATIO: f64 = flexible::DAMPING_RATIO;
    }

    /// The crankshaft's bending across the throws (docs/model.md section 4.10): the
    /// straight Euler-Bernoulli beam of the journal, pin and web sections of
    /// [`torsion`] (the same throw), of the steel of Table 5.3. The defaults of
    /// `crank_train_inline`'s `youngs_modulus` and `web_depth` (with `crankshaft_bending`
    /// the beam is coupled into the crank train's dynamics; it adds no other number: the
    /// segments' masses are those of Table 5.2 at their pins, and there is no structural
    /// damping to take from the thesis, the films damp the bending).
    pub mod bending {
        use super::super::{bearing, big_end, engine, flexible};
        /// Young's modulus of the crankshaft steel, Pa (Table 5.3: 205 GPa).
        pub const YOUNGS_MODULUS: f64 = flexible::STEEL_YOUNGS_MODULUS;
        /// Depth of a web along its throw, m. **Assumption**: from the journal's far edge
        /// to the pin's far edge, `r + (D_j + D_p) / 2` = 55.56 + 30 + 25 = 110.6 mm (the
        /// counterweight, on the other side of the axis, not counted): the thesis gives no
        /// drawing, and the beam model of the E6 crankshaft (`flexbody::e6`) models its
        /// webs as radial members, which a straight beam cannot.
        pub const WEB_DEPTH: f64 = engine::CRANK_RADIUS + bearing::RADIUS + big_end::RADIUS;
    }

    /// The torsional vibration damper of `scenarios/i4_1800rpm_damper.toml`: a steel
    /// inertia ring at the free (front) end, tuned by Den Hartog's rule to the first
    /// torsional mode (`crank_train::physics::torsion::den_hartog_optimum`). The E6 has no
    /// damper (a single cylinder has no torsional mode to speak of), so the ring is an
    /// **assumption**: the inertia ring of a pulley damper of a car inline-4's crank
    /// pulley size (160 mm outside, 25 mm wide). With the E6 inline-4's first-mode modal
    /// inertia referred to the front throw (0.0838 kg m^2, docs/model.md section 4.9) it
    /// gives the mass ratio `mu = 0.117`, inside the 0.05-0.25 of tuned dampers (a
    /// larger ring damps more but weighs on the crank nose).
    pub mod damper {
        use super::super::flexible;
        /// Outside radius of the ring, m. **Assumption** (module docs): 80 mm.
        pub const RING_OUTER_RADIUS: f64 = 0.080;
        /// Inside radius of the ring (on its elastomer or spring), m. **Assumption**: 55 mm.
        pub const RING_INNER_RADIUS: f64 = 0.055;
        /// Axial width of the ring, m. **Assumption**: 25 mm.
        pub const RING_WIDTH: f64 = 0.025;
        /// Polar inertia of the ring, kg m^2: **derived**, the steel annulus
        /// `rho pi w (R_o^4 - R_i^4) / 2` (density Table 5.3): 0.00981 kg m^2.
        pub const INERTIA: f64 = flexible::STEEL_DENSITY * std::f64::consts::PI * RING_WIDTH * (RING_OUTER_RADIUS * RING_OUTER_RADIUS * RING_OUTER_RADIUS * RING_OUTER_RADIUS - RING_INNER_RADIUS * RING_INNER_RADIUS * RING_INNER_RADIUS * RING_INNER_RADIUS) / 2.0;
    }
}

/// Main journal bearings (thesis Table 5.6).
pub mod bearing {
    /// Journal radius, m (Table 5.6: 30 mm).
    pub const RADIUS: f64 = 0.030;
    /// Bearing length, m (Table 5.6: 40 mm).
    pub const LENGTH: f64 = 0.040;
    /// Radial clearance, m (Table 5.6: 30 um).
    pub const CLEARANCE: f64 = 30e-6;
    /// Isothermal viscosity, Pa s (Table 5.6 prints "18 Pa.s", an OCR or unit
    /// slip for 18 cP = 0.018 Pa s: SAE 15W-40 at 78 C by eq. 4.67, a main
    /// bearing's oil temperature).
    pub const VISCOSITY: f64 = 0.018;
    /// Composite RMS roughness journal/bush, m. **Assumption**: the thesis
    /// gives none for the bearings; 0.5 um (ground journal, bearing overlay).
    pub const SIGMA: f64 = 0.5e-6;
    /// Young's modulus of the journal, Pa. **Assumption**: steel (EN353, Table 5.2).
    pub const E_JOURNAL: f64 = 200e9;
    /// Poisson's ratio of the journal. **Assumption**: steel.
    pub const NU_JOURNAL: f64 = 0.3;
    /// Young's modulus of the bearing lining, Pa. **Assumption**: aluminium alloy.
    pub const E_LINING: f64 = 70e9;
    /// Poisson's ratio of the bearing lining. **Assumption**: aluminium alloy.
    pub const NU_LINING: f64 = 0.33;
}

/// Connecting-rod big-end bearing. The thesis models the big end as a joint
/// (sec. 5.5, and its list of further work in ch. 8: "the big-end and small-end
/// bearings are not included in the current model"): it gives no dimensions, so
/// every number here is an **assumption**, chosen for a rod of this size (bore
/// 76.2 mm, stroke 111.1 mm) and marked with its reason. The lubricant is the main
/// bearings' ([`bearing::VISCOSITY`], [`bearing::SIGMA`] and the elastic data apply).
pub mod big_end {
    /// Crank-pin (journal) radius, m. **Assumption**: a 50 mm pin, 0.66 of the bore,
    /// a usual proportion for an engine of this size (no source at hand gives the
    /// E6's); smaller than the 60 mm main journals (Table 5.6), as crank pins are.
    pub const RADIUS: f64 = 0.025;
    /// Bearing width, m. **Assumption**: 22 mm, a width-to-diameter ratio 0.44 (big
    /// ends are narrower than main bearings: the main bearings' L/D is 0.67).
    pub const LENGTH: f64 = 0.022;
    /// Radial clearance, m. **Assumption**: 30 um, as the main bearings (Table 5.6),
    /// a relative clearance c/R = 1.2e-3 within the usual 0.5-1.5e-3.
    pub const CLEARANCE: f64 = 30e-6;
}

/// Piston skirt (thesis Tables 5.8 and 5.9).
pub mod skirt {
    /// Radial skirt clearance, m. **Assumption**: the thesis gives none; 40 um.
    pub const CLEARANCE: f64 = 40e-6;
    /// Contact width (circumferential), m (Table 5.8: 58 mm).
    pub const WIDTH: f64 = 0.058;
    /// Contact length (axial), m (Table 5.8: 20 mm).
    pub const LENGTH: f64 = 0.020;
    /// Profile radius of each contact, m (Table 5.8: 0.5 m).
    pub const RADIUS: f64 = 0.5;
    /// Composite RMS roughness, m (Table 5.9: 2 um).
    pub const SIGMA: f64 = 2e-6;
    /// Young's modulus of the liner (sleeve), Pa (Table 5.9).
    pub const E_LINER: f64 = 200e9;
    /// Poisson's ratio of the liner (Table 5.9).
    pub const NU_LINER: f64 = 0.3;
    /// Young's modulus of the piston, Pa (Table 5.9).
    pub const E_PISTON: f64 = 70e9;
    /// Poisson's ratio of the piston (Table 5.9).
    pub const NU_PISTON: f64 = 0.33;
}

/// Greenwood-Tripp roughness data (thesis Table 5.9, used for every conjunction).
pub mod roughness {
    /// zeta beta sigma (Table 5.9: 0.055).
    pub const ZETA_BETA_SIGMA: f64 = 0.055;
    /// sigma / beta (Table 5.9: 0.001).
    pub const SIGMA_OVER_BETA: f64 = 1e-3;
}

/// Top compression ring (thesis Table 5.10).
pub mod ring {
    /// Total radial ring tension, N (Table 5.10: 65 N, constant, sec. 5.5.7).
    pub const TENSION: f64 = 65.0;
    /// Face profile radius, m (Table 5.10: 0.01 m).
    pub const FACE_RADIUS: f64 = 0.01;
    /// Axial ring height, m (Table 5.10: 3 mm).
    pub const HEIGHT: f64 = 3e-3;
    /// Mean ring radius, m (Table 5.10: 37 mm).
    pub const RADIUS: f64 = 0.037;
    /// Composite RMS roughness ring/liner, m. **Assumption**: the thesis gives
    /// none for the ring (sec. 4.1 discusses honed liners); 0.4 um.
    pub const SIGMA: f64 = 0.4e-6;
    /// Young's modulus of the ring, Pa. **Assumption**: steel.
    pub const E_RING: f64 = 200e9;
    /// Poisson's ratio of the ring. **Assumption**: steel.
    pub const NU_RING: f64 = 0.3;

    // --- Ring axial dynamics and the rough-film model (ring_pack) ---

    /// Density of the ring, kg/m^3. **Assumption**: steel (7850 kg/m^3), as
    /// [`E_RING`].
    pub const DENSITY: f64 = 7850.0;
    /// Radial wall width of the ring, m. **Assumption**: the thesis gives
    /// none; 3.2 mm = bore / 24, the usual radial wall of a compression ring
    /// of this bore. It sets the ring's axial gas-force area `2 pi r w` and, with
    /// the density, its mass.
    pub const RADIAL_WIDTH: f64 = 3.2e-3;
    /// Ring mass, kg: **derived**, density times the full annulus
    /// `2 pi RADIUS * HEIGHT * RADIAL_WIDTH` (the ring gap neglected): 17.5 g.
    pub const MASS: f64 = DENSITY * 2.0 * std::f64::consts::PI * RADIUS * HEIGHT * RADIAL_WIDTH;
    /// Share of the composite roughness variance carried by the liner (the
    /// surface that moves relative to the ring), `sigma_liner^2 / sigma^2`.
    /// **Assumption**: 0.5 (equal roughness): the thesis gives only the
    /// composite sigma; with 0.5 the Patir-Cheng shear flow factor vanishes.
    pub const LINER_ROUGHNESS_SHARE: f64 = 0.5;
}

/// The second ring, the oil control ring and the gas paths of the three-ring
/// pack (`ring_pack3`). The thesis models the top ring only (sec. 5.5.7) and
/// gives no second ring, oil ring, land or gap data: every number here is an
/// **assumption**, with its reason; the top ring is [`ring`].
pub mod ring_pack {
    use std::f64::consts::PI;

    /// Gas constant of the land gas, J/(kg K): air (burned gas differs by ~3 %).
    pub const GAS_CONSTANT: f64 = 287.05;
    /// Ratio of specific heats of the land gas: air at 400 K (1.395), rounded.
    pub const GAMMA: f64 = 1.4;
    /// Temperature of the gas in the lands and grooves, K. **Assumption**: the
    /// gas squeezed into the narrow top-land crevice takes the wall temperature
    /// within a fraction of a millisecond (Namazian and Heywood 1982 take the
    /// crevice gas at the wall temperature); 400 K, between the liner at TDC
    /// (398 K, [`super::liner::T_TDC`]) and a typical piston land (420-470 K).
    pub const GAS_TEMPERATURE: f64 = 400.0;
    /// Discharge coefficient of the ring gaps and flank clearances.
    /// **Assumption**: 0.7, within the 0.6-0.86 used in ring-pack gas models
    /// (sharp-edged slots).
    pub const DISCHARGE_COEFFICIENT: f64 = 0.7;

    /// Top ring gap flow area, m^2. **Assumption**: the closed gap (0.25 mm,
    /// about 0.0033 bore, the usual cold fitting gap of this bore) times the
    /// second-land clearance to the liner (0.4 mm) = 0.1 mm^2.
    pub const TOP_GAP_AREA: f64 = 0.25e-3 * 0.4e-3;
    /// Second ring gap flow area, m^2. **Assumption**: 0.2 mm^2, twice the top
    /// ring's (the second gap is made larger than the top gap so that the
    /// second land does not hold pressure and lift the top ring).
    pub const SECOND_GAP_AREA: f64 = 0.2e-6;
    /// Oil control ring gap flow area, m^2. **Assumption**: 0.3 mm^2 (wide
    /// gap, little sealing duty).
    pub const OIL_GAP_AREA: f64 = 0.3e-6;
    /// Axial side clearance of each ring in its groove, m. **Assumption**:
    /// 40 um (groove height minus ring height, typical 30-60 um).
    pub const SIDE_CLEARANCE: f64 = 40e-6;
    /// Oil drain area from the oil ring groove to the inside of the piston
    /// (crankcase), m^2. **Assumption**: 8 drain holes of 1.5 mm.
    pub const OIL_DRAIN_AREA: f64 = 8.0 * PI / 4.0 * 1.5e-3 * 1.5e-3;

    /// Second land height (ring 1 to ring 2), m. **Assumption**: 4 mm.
    pub const LAND2_HEIGHT: f64 = 4e-3;
    /// Third land height (ring 2 to the oil ring), m. **Assumption**: 4 mm.
    pub const LAND3_HEIGHT: f64 = 4e-3;
    /// Radial clearance of the second land to the liner, m. **Assumption**: 0.4 mm.
    pub const LAND2_CLEARANCE: f64 = 0.4e-3;
    /// Radial clearance of the third land to the liner, m. **Assumption**: 0.5 mm.
    pub const LAND3_CLEARANCE: f64 = 0.5e-3;
    /// Second land gas volume, m^3: **derived**, pi bore height clearance.
    pub const LAND2_VOLUME: f64 = PI * super::engine::BORE * LAND2_HEIGHT * LAND2_CLEARANCE;
    /// Third land gas volume, m^3: **derived**, as [`LAND2_VOLUME`].
    pub const LAND3_VOLUME: f64 = PI * super::engine::BORE * LAND3_HEIGHT * LAND3_CLEARANCE;
    /// Gas volume behind a ring in its groove, m^3. **Assumption**: a 0.5 mm
    /// radial back clearance over the 3 mm groove height, round the ring radius.
    pub const GROOVE_VOLUME: f64 = 2.0 * PI * super::ring::RADIUS * 0.5e-3 * 3e-3;

    /// Second ring total radial tension, N. **Assumption**: the top ring's
    /// 65 N ([`super::ring::TENSION`]; the thesis gives none).
    pub const SECOND_TENSION: f64 = super::ring::TENSION;
    /// Second ring face profile radius, m. **Assumption**: the top ring's
    /// 10 mm. A real second ring is taper faced; the symmetric crown of the
    /// film model cannot represent the taper (its scraping asymmetry is not modelled).
    pub const SECOND_FACE_RADIUS: f64 = super::ring::FACE_RADIUS;
    /// Second ring height, m. **Assumption**: the top ring's 3 mm.
    pub const SECOND_HEIGHT: f64 = super::ring::HEIGHT;
    /// Second ring below the crown, m: **derived**, top ring position + its
    /// height + the second land.
    pub const SECOND_BELOW_CROWN: f64 = super::layout::RING_BELOW_CROWN + super::ring::HEIGHT + LAND2_HEIGHT;

    /// Oil ring: number of lands (twin-land ring).
    pub const OIL_LANDS: u32 = 2;
    /// Oil ring: axial width of each land, m. **Assumption**: 0.4 mm.
    pub const OIL_LAND_WIDTH: f64 = 0.4e-3;
    /// Oil ring: crown radius of each land, m. **Assumption**: 5 mm (a lapped
    /// land whose edges stand 4 um off the liner: (0.2 mm)^2 / (2 x 5 mm)).
    pub const OIL_LAND_RADIUS: f64 = 5e-3;
    /// Oil ring: total radial tension (expander and ring), N. **Assumption**:
    /// a contact unit pressure of 1 MPa on the two lands, F = 1 MPa x 2 pi
    /// r x 2 x 0.4 mm = 186 N (twin-land rings run at about 1-2 MPa).
    pub const OIL_TENSION: f64 = 1e6 * 2.0 * PI * super::ring::RADIUS * 2.0 * OIL_LAND_WIDTH;
    /// Oil ring height (groove height), m. **Assumption**: 4 mm.
    pub const OIL_HEIGHT: f64 = 4e-3;
    /// Oil ring radial wall width, m. **Assumption**: 2.5 mm.
    pub const OIL_RADIAL_WIDTH: f64 = 2.5e-3;
    /// Oil ring mass, kg: **derived**, steel annulus as [`super::ring::MASS`].
    pub const OIL_MASS: f64 = super::ring::DENSITY * 2.0 * PI * super::ring::RADIUS * OIL_HEIGHT * OIL_RADIAL_WIDTH;
    /// Oil ring below the crown, m: **derived**, second ring position + its
    /// height + the third land.
    pub const OIL_BELOW_CROWN: f64 = SECOND_BELOW_CROWN + SECOND_HEIGHT + LAND3_HEIGHT;

    /// Standard conditions of the blow-by volume flow (DIN 1343 normal
    /// conditions): pressure, Pa.
    pub const STANDARD_PRESSURE: f64 = 1.01325e5;
    /// Standard conditions of the blow-by volume flow (DIN 1343): temperature, K (0 C).
    pub const STANDARD_TEMPERATURE: f64 = 273.15;
}

/// Liner temperature (thesis Fig. 5.19).
pub mod liner {
    /// Liner temperature at TDC, K (Fig. 5.19: 125 C).
    pub const T_TDC: f64 = 398.15;
    /// Liner temperature at BDC, K (Fig. 5.19: 90 C; linear in between, an
    /// assumption: the figure's curve is not in the OCR text).
    pub const T_BDC: f64 = 363.15;
}

/// Lubricant, SAE 15W-40 (thesis eqs 4.67 and 5.7).
pub mod lubricant {
    /// Vogel constant a of ln(eta [cP]) = a + b / (T [K] - c) (eq. 4.67).
    pub const VOGEL_A: f64 = -1.845;
    /// Vogel constant b, K (eq. 4.67).
    pub const VOGEL_B: f64 = 700.81;
    /// Vogel constant c, K (eq. 4.67).
    pub const VOGEL_C: f64 = 203.0;
    /// Density, kg/m^3. **Assumption**: typical of SAE 15W-40 at 100 C.
    pub const DENSITY: f64 = 870.0;
    /// Specific heat, J/(kg K). **Assumption**: typical mineral oil.
    pub const SPECIFIC_HEAT: f64 = 2000.0;
    /// Thermal conductivity, W/(m K). **Assumption**, chosen so that the
    /// diffusivity k / (rho c_p) = 7.36e-8 m^2/s matches the thesis's 7.38e-8
    /// m^2/s at 100 C (eq. 5.7) to 0.3 %.
    pub const CONDUCTIVITY: f64 = 0.128;
    /// Thermal diffusivity at 100 C, m^2/s (thesis eq. 5.7), for checking the above.
    pub const DIFFUSIVITY_THESIS: f64 = 7.38e-8;
}

/// Boundary friction (thesis sec. 4.4).
pub mod friction {
    /// Eyring shear stress tau0, Pa (sec. 4.4: 2 MPa).
    pub const TAU0: f64 = 2e6;
    /// Pressure coefficient of the boundary shear strength varsigma (sec. 4.4: 0.17).
    pub const VARSIGMA: f64 = 0.17;
}

/// Flexible parts (thesis sec. 3.1 and Table 6.3).
pub mod flexible {
    /// Modal damping ratio of the flexible parts (sec. 3.1: 1 %).
    pub const DAMPING_RATIO: f64 = 0.01;
    /// Crankshaft first mode, FE / hammer test, Hz (Table 6.3).
    pub const CRANK_MODE_1: (f64, f64) = (415.0, 406.0);
    /// Crankshaft second mode, FE / hammer test, Hz (Table 6.3).
    pub const CRANK_MODE_2: (f64, f64) = (513.0, 519.0);
    /// Connecting rod first mode, FE / hammer test, Hz (Table 6.3).
    pub const CONROD_MODE_1: (f64, f64) = (569.0, 636.0);
    /// Flywheel first mode, FE / hammer test, Hz (Table 6.3).
    pub const FLYWHEEL_MODE_1: (f64, f64) = (1345.0, 1330.0);
    /// Young's modulus of the steel crankshaft, rod and flywheel, Pa (Table 5.3: 205 GPa).
    pub const STEEL_YOUNGS_MODULUS: f64 = 205.0e9;
    /// Poisson's ratio of the steel parts (Table 5.3).
    pub const STEEL_POISSON: f64 = 0.29;
    /// Density of the steel parts, kg/m^3 (Table 5.3).
    pub const STEEL_DENSITY: f64 = 7850.0;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stroke is twice the crank radius and 4.375 in (thesis sec. 5.3).
    #[test]
    fn geometry_in_inches() {
        assert!((engine::STROKE - 4.375 * 0.0254).abs() < 1e-12);
        assert!((engine::BORE - 3.0 * 0.0254).abs() < 1e-12);
        assert_eq!(engine::CRANK_RADIUS * 2.0, engine::STROKE);
    }

    /// The assumed oil conductivity reproduces the thesis's diffusivity (eq. 5.7) to 0.5 %.
    #[test]
    fn oil_diffusivity_matches_the_thesis() {
        let alpha = lubricant::CONDUCTIVITY / (lubricant::DENSITY * lubricant::SPECIFIC_HEAT);
        assert!((alpha / lubricant::DIFFUSIVITY_THESIS - 1.0).abs() < 5e-3, "{alpha}");
    }

    /// The bearings' isothermal 0.018 Pa s (Table 5.6) is the Vogel oil (eq. 4.67) at
    /// T = c + b / (ln 18 - a) = 351 K (78 C), a plausible main-bearing oil temperature
    /// (hand inversion of eq. 4.67).
    #[test]
    fn bearing_viscosity_is_the_oil_at_78_c() {
        let t = lubricant::VOGEL_C + lubricant::VOGEL_B / ((bearing::VISCOSITY * 1e3).ln() - lubricant::VOGEL_A);
        assert!((t - 351.0).abs() < 1.0, "{t}");
    }

    /// Every body's inertia data passes the admissibility checks.
    #[test]
    fn every_e6_inertia_is_admissible() {
        use admissibility::*;
        principal_moments("flywheel_inertia", inertia::FLYWHEEL_INERTIA).unwrap();
        principal_moments("crankshaft_inertia", inertia::CRANKSHAFT_INERTIA).unwrap();
        principal_moments("crankshaft_inertia_com", inertia::CRANKSHAFT_INERTIA_COM).unwrap();
        principal_moments("piston_inertia", inertia::PISTON_INERTIA).unwrap();
        rod_between_pins(
            "conrod_inertia",
            inertia::CONROD_MASS,
            inertia::CONROD_IZZ_COM,
            inertia::CONROD_COM_FROM_BIG_END,
            engine::CONROD_LENGTH,
        )
        .unwrap();
    }

    /// Table 5.2's flywheel inertias are a uniform disc's, J_p = m R^2 / 2 and J_d =
    /// m R^2 / 4 + m h^2 / 12, of R = 240 mm and h = 120 mm (hand inversion: R^2 = 2 x
    /// 2.454628 / 85.23 = 0.0576000 m^2, h^2 = 12 x (1.32959 - 1.227314) / 85.23 =
    /// 0.0144000 m^2): so the diametral inertia Ixx belongs with the polar one, a
    /// plausible flywheel of the 110 mm overhang's engine.
    #[test]
    fn flywheel_inertias_are_a_uniform_discs() {
        let [ixx, iyy, izz] = inertia::FLYWHEEL_INERTIA;
        let m = inertia::FLYWHEEL_MASS;
        let (r, h) = (0.240, 0.120);
        assert_eq!(ixx, iyy);
        // measured: 1.6e-6 (Izz) and 1.5e-6 (Ixx), Table 5.2's six figures: bound 5e-6
        assert!((izz / (m * r * r / 2.0) - 1.0).abs() < 5e-6, "{izz}");
        assert!((ixx / (m * r * r / 4.0 + m * h * h / 12.0) - 1.0).abs() < 5e-6, "{ixx}");
    }

    /// The crankshaft's inertia about its centre of mass: Table 5.2 about the axis minus
    /// m y_c^2 = 14.96 x 6.8037e-3^2 = 6.925e-4 kg m^2 on x and z (hand calculation).
    #[test]
    fn crankshaft_parallel_axis() {
        let i = inertia::CRANKSHAFT_INERTIA_COM;
        assert!((i[0] - (0.246534 - 6.925e-4)).abs() < 1e-7, "{i:?}");
        assert_eq!(i[1], 0.236228);
        assert!((i[2] - (0.030071 - 6.925e-4)).abs() < 1e-7, "{i:?}");
    }

    /// Damper ring: 7850 pi 0.025 (0.080^4 - 0.055^4) / 2 = 7850 x 0.078540 x
    /// (4.0960e-5 - 9.1506e-6) / 2 = 0.0098058 kg m^2 (hand calculation); an annulus (inner
    /// radius below the outer) of positive width, so physically admissible.
    #[test]
    fn damper_ring_is_the_steel_annulus() {
        use inline::damper::*;
        assert!((INERTIA - 0.0098058).abs() < 1e-7, "{INERTIA}");
        assert!(RING_INNER_RADIUS > 0.0 && RING_INNER_RADIUS < RING_OUTER_RADIUS && RING_WIDTH > 0.0);
    }

    /// Ring mass: 7850 * 2 pi 0.037 * 0.003 * 0.0032 = 0.0175195 kg (hand calculation).
    #[test]
    fn ring_mass_is_the_steel_annulus() {
        assert!((ring::MASS - 0.0175195).abs() < 1e-7, "{}", ring::MASS);
    }

    /// Ring pack volumes and the oil ring tension (hand calculation): land 2 =
    /// pi 0.0762 x 4e-3 x 0.4e-3 = 3.830e-7 m^3; the oil ring 1 MPa x 2 pi 0.037 x 0.8e-3 = 186.0 N.
    #[test]
    fn ring_pack_derived_values() {
        assert!((ring_pack::LAND2_VOLUME - 3.830e-7).abs() < 1e-10, "{}", ring_pack::LAND2_VOLUME);
        assert!((ring_pack::OIL_TENSION - 185.98).abs() < 0.01, "{}", ring_pack::OIL_TENSION);
        assert!((ring_pack::OIL_BELOW_CROWN - 0.022).abs() < 1e-12);
    }

    /// The centre-of-mass inertia is the parallel-axis transfer of the big-end value:
    /// 0.045745 - 2.01 * 0.01113025 = 0.0233732 kg m^2 (hand calculation).
    #[test]
    fn conrod_parallel_axis() {
        assert!((inertia::CONROD_IZZ_COM - 0.0233732).abs() < 1e-7, "{}", inertia::CONROD_IZZ_COM);
    }
}
