//! # crank_train_inline: the N-cylinder inline crank train as one FMU
//!
//! One rigid crankshaft-flywheel body with 1 to 6 throws floating in N + 1 main
//! bearings, and per cylinder a connecting rod and a piston with its secondary
//! motion (docs/model.md section 4.8; the physics is
//! [`crank_train::physics::inline`], the single-cylinder model's bodies repeated per
//! throw). `cylinders`, `throw_angle_<c>` and `firing_order` set the engine.
//!
//! ## Why one FMU with per-cylinder variables up to six
//! The variables of cylinder `c` (1-based) carry the suffix `_<c>` (`f_gas_3`,
//! `piston_s_3`, `theta_3`, `skirt_f_tt_3__d_piston_e_top_3`), those of main
//! bearing `j` the prefix `mb<j>_` (`mb1_fx` .. `mb7_fx`): every variable exists for
//! six cylinders and seven bearings whatever `cylinders` is, so the model
//! description does not depend on a parameter and every FMI 2.0 importer reads it
//! (FMI 3.0 arrays with a structural parameter would need an FMI 3.0 importer that
//! resizes, and one build per cylinder count would multiply the FMUs). The outputs of
//! absent cylinders and bearings are 0 and their inputs are ignored.
//!
//! Inputs, signs and the interface-Jacobian inputs `<F>__d_<k>` are those of the
//! single-cylinder `crank_train` (docs/model.md sections 1, 4.6, 8), per cylinder and
//! per bearing. `theta_<c>` is cylinder `c`'s own cycle angle (0 at its firing TDC),
//! what its combustion unit takes as `theta`.
//!
//! `ideal_big_end = false` lets every crank pin float in its big-end clearance (docs/model.md
//! sections 4.7, 4.8): per cylinder the inputs `be_fx_<c>, be_fy_<c>, be_torque_<c>` (a
//! journal-bearing unit's film force in the rod frame and torque), their interface Jacobians
//! `be_f<a>_<c>__d_be_<b>_<c>` and the outputs `be_x_<c>, be_y_<c>, be_vx_<c>, be_vy_<c>,
//! be_omega_<c>`, in the frames and signs of the single-cylinder `crank_train`'s `be_*`.
//! They are declared last, so that the value references of everything else stay as they were.
//!
//! `crankshaft_bending = true` couples the crankshaft's bending across the throws into the
//! dynamics (docs/model.md section 4.10): the beam of the torsion's throw sections
//! (`journal_diameter` .. `web_width`) in `youngs_modulus`, with the webs `web_depth` deep,
//! and with `flywheel_tilt` (default) the flywheel's slope (outputs `flywheel_slope_x/y`).
//!
//! Architecture invariant: this file only maps FMI variables to the physics; the whole
//! state is the serialisable [`InlineCrankTrainUnit`] (beside it, never serialized, a
//! cache of the next step's start from the outputs last read, and in the train the end
//! state's kinematics and mass factors, `StateCache`, dropped by every state copy; neither
//! changes a result).

#![forbid(unsafe_code)]
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crank_train::physics::inline::{self as phys, big_end_input, Inline, InlineLoads, InlinePartials, InlinePath, InlineTrain, StepStart, MAX_BEARINGS, MAX_CYLINDERS, N_INPUTS};
use crank_train::physics::integrator::Tolerances;
use crank_train::physics::model::Params;
use crank_train::physics::crank_beam::BendingData;
use crank_train::physics::torsion::{Damper, Torsion, TorsionCoupling, TorsionData, TorsionState};
use fmu_export::{boolean, declare_variables, integer, real, string, Ctx, ModelSpec, StepOutcome, Store, Unit, UnitError, VarSpec, Vr};
use serde::{Deserialize, Serialize};

/// Names of a cylinder's force inputs (suffix `_<c>`), in [`InlineLoads::from_array`] order.
const CYL_INPUTS: [&str; 7] = ["f_gas", "skirt_f_tt", "skirt_f_ta", "skirt_f_bt", "skirt_f_ba", "skirt_friction", "ring_friction"];
/// A cylinder's outputs (suffix `_<c>`), with unit and description.
const CYL_OUTPUTS: [(&str, &str, &str); 11] = [
    ("theta", "rad", "Cycle angle of this cylinder, 0 at its firing TDC (theta - its firing angle)"),
    ("piston_y", "m", "Piston pin position along Y"),
    ("piston_s", "m", "Piston distance below its TDC position"),
    ("piston_v", "m/s", "Piston axial velocity, positive towards the head"),
    ("piston_a_kinematic", "m/s2", "Piston axial acceleration of the rigid slider crank at this cylinder's crank angle and the crank speed"),
    ("piston_e_top", "m", "Lateral displacement of the top skirt edge, + towards major thrust"),
    ("piston_e_bot", "m", "Lateral displacement of the bottom skirt edge"),
    ("piston_de_top", "m/s", "Lateral velocity of the top skirt edge"),
    ("piston_de_bot", "m/s", "Lateral velocity of the bottom skirt edge"),
    ("piston_tilt", "rad", "Piston tilt about +Z"),
    ("piston_a", "m/s2", "Piston axial acceleration (depends on the force inputs)"),
];
const SKIRT_FORCES: [&str; 4] = ["tt", "ta", "bt", "ba"];
const EDGE_KINEMATICS: [(&str, &str); 4] = [("e_top", "N/m"), ("e_bot", "N/m"), ("de_top", "N.s/m"), ("de_bot", "N.s/m")];
const JOURNAL_KINEMATICS: [(&str, &str); 4] = [("x", "N/m"), ("y", "N/m"), ("vx", "N.s/m"), ("vy", "N.s/m")];

/// The value references of one cylinder's variables.
pub struct CylVars {
    pub inputs: [Vr; 7],
    /// `skirt_f_<f>_<c>__d_piston_<b>_<c>`, `f` in `tt, ta, bt, ba`, `b` in `e_top, e_bot, de_top, de_bot`.
    pub partials: [[Vr; 4]; 4],
    pub outputs: [Vr; 11],
}

impl CylVars {
    pub const WIDTH: u32 = 7 + 16 + 11;
    pub const fn at(first: u32) -> CylVars {
        CylVars {
            inputs: consecutive(first),
            partials: [consecutive(first + 7), consecutive(first + 11), consecutive(first + 15), consecutive(first + 19)],
            outputs: consecutive(first + 23),
        }
    }
}

/// `N` value references numbered from `first` on.
const fn consecutive<const N: usize>(first: u32) -> [Vr; N] {
    let mut v = [Vr(0); N];
    let mut k = 0;
    while k < N {
        v[k] = Vr(first + k as u32);
        k += 1;
    }
    v
}

fn cyl_vars(c: usize) -> Vec<VarSpec> {
    let mut v = Vec::new();
    for name in CYL_INPUTS {
        v.push(real(&format!("{name}_{c}")).input().start(0.0).unit("N").describe(&format!("Cylinder {c}: {name} as in the single-cylinder crank_train")));
    }
    for f in SKIRT_FORCES {
        for (k, unit) in EDGE_KINEMATICS {
            v.push(real(&format!("skirt_f_{f}_{c}__d_piston_{k}_{c}")).input().start(0.0).unit(unit).describe(&format!("Interface Jacobian d skirt_f_{f}_{c} / d piston_{k}_{c} at the step start (0 = none)")));
        }
    }
    for (name, unit, text) in CYL_OUTPUTS {
        let o = real(&format!("{name}_{c}")).output().unit(unit).describe(&format!("Cylinder {c}: {text}"));
        v.push(if name == "piston_a" { o } else { o.no_feedthrough() });
    }
    v
}

/// The value references of one main bearing's variables.
pub struct MbVars {
    /// `mb<j>_fx, mb<j>_fy, mb<j>_torque`.
    pub inputs: [Vr; 3],
    /// `mb<j>_f<a>__d_mb<j>_<b>`, `a` in `x, y`, `b` in `x, y, vx, vy`.
    pub partials: [[Vr; 4]; 2],
    /// `mb<j>_x, mb<j>_y, mb<j>_vx, mb<j>_vy`.
    pub outputs: [Vr; 4],
}

impl MbVars {
    pub const WIDTH: u32 = 3 + 8 + 4;
    pub const fn at(first: u32) -> MbVars {
        MbVars { inputs: consecutive(first), partials: [consecutive(first + 3), consecutive(first + 7)], outputs: consecutive(first + 11) }
    }
}

/// The value references of one cylinder's big-end variables (suffix `_<c>`).
pub struct BeVars {
    /// `be_fx_<c>, be_fy_<c>, be_torque_<c>`.
    pub inputs: [Vr; 3],
    /// `be_f<a>_<c>__d_be_<b>_<c>`, `a` in `x, y`, `b` in `x, y, vx, vy`.
    pub partials: [[Vr; 4]; 2],
    /// `be_x_<c>, be_y_<c>, be_vx_<c>, be_vy_<c>, be_omega_<c>`.
    pub outputs: [Vr; 5],
}

impl BeVars {
    pub const WIDTH: u32 = 3 + 8 + 5;
    pub const fn at(first: u32) -> BeVars {
        BeVars { inputs: consecutive(first), partials: [consecutive(first + 3), consecutive(first + 7)], outputs: consecutive(first + 11) }
    }
}

/// Cylinder `c`'s big-end variables: those of the single-cylinder `crank_train` (`be_fx` ..
/// `be_omega`, the same frames and signs) with the suffix `_<c>`.
fn be_vars(c: usize) -> Vec<VarSpec> {
    let mut v = vec![
        real(&format!("be_fx_{c}")).input().start(0.0).unit("N").describe(&format!("Cylinder {c}: big-end bearing force on the crank pin, rod frame x (transverse in the swing plane; +X at TDC); ignored with ideal_big_end")),
        real(&format!("be_fy_{c}")).input().start(0.0).unit("N").describe(&format!("Cylinder {c}: big-end bearing force on the crank pin, rod frame y (along the rod towards the small end); ignored with ideal_big_end")),
        real(&format!("be_torque_{c}")).input().start(0.0).unit("N.m").describe(&format!("Cylinder {c}: big-end bearing torque on the crank pin about +Z (friction opposing be_omega_{c} > 0 is negative); the rod takes the reaction; ignored with ideal_big_end")),
    ];
    for a in ["x", "y"] {
        for (b, unit) in JOURNAL_KINEMATICS {
            v.push(real(&format!("be_f{a}_{c}__d_be_{b}_{c}")).input().start(0.0).unit(unit).describe(&format!("Interface Jacobian d be_f{a}_{c} / d be_{b}_{c} at the step start, rod frame (0 = none)")));
        }
    }
    for (b, unit, text) in [
        ("x", "m", "crank-pin centre relative to the big-end eye centre, rod frame x (0 with ideal_big_end)"),
        ("y", "m", "crank-pin centre relative to the big-end eye centre, rod frame y (along the rod towards the small end)"),
        ("vx", "m/s", "rate of be_x (velocity of the pin seen from the rotating big-end eye)"),
        ("vy", "m/s", "rate of be_y"),
        ("omega", "rad/s", "angular speed of the crank pin relative to the connecting rod, omega - rod angle' (the big-end bearing's omega)"),
    ] {
        v.push(real(&format!("be_{b}_{c}")).output().no_feedthrough().unit(unit).describe(&format!("Cylinder {c}: {text}")));
    }
    v
}

fn mb_vars(j: usize) -> Vec<VarSpec> {
    let mut v = vec![
        real(&format!("mb{j}_fx")).input().start(0.0).unit("N").describe(&format!("Main bearing {j} (from the front): force on the journal, X")),
        real(&format!("mb{j}_fy")).input().start(0.0).unit("N").describe(&format!("Main bearing {j}: force on the journal, Y")),
        real(&format!("mb{j}_torque")).input().start(0.0).unit("N.m").describe(&format!("Main bearing {j}: torque on the crankshaft about +Z (friction opposing omega > 0 is negative)")),
    ];
    for a in ["x", "y"] {
        for (b, unit) in JOURNAL_KINEMATICS {
            v.push(real(&format!("mb{j}_f{a}__d_mb{j}_{b}")).input().start(0.0).unit(unit).describe(&format!("Interface Jacobian d mb{j}_f{a} / d mb{j}_{b} at the step start (0 = none)")));
        }
    }
    for (b, unit, text) in [("x", "m", "journal centre X relative to the bushing centre"), ("y", "m", "journal centre Y"), ("vx", "m/s", "journal centre velocity X"), ("vy", "m/s", "journal centre velocity Y")] {
        v.push(real(&format!("mb{j}_{b}")).output().no_feedthrough().unit(unit).describe(&format!("Main bearing {j}: {text}")));
    }
    v
}

declare_variables! {
    pub fn variables;
    CYL_1: CylVars = cyl_vars(1);
    CYL_2: CylVars = cyl_vars(2);
    CYL_3: CylVars = cyl_vars(3);
    CYL_4: CylVars = cyl_vars(4);
    CYL_5: CylVars = cyl_vars(5);
    CYL_6: CylVars = cyl_vars(6);
    MB_1: MbVars = mb_vars(1);
    MB_2: MbVars = mb_vars(2);
    MB_3: MbVars = mb_vars(3);
    MB_4: MbVars = mb_vars(4);
    MB_5: MbVars = mb_vars(5);
    MB_6: MbVars = mb_vars(6);
    MB_7: MbVars = mb_vars(7);
    THETA = real("theta").output().no_feedthrough().unit("rad").describe("Crank angle, unwrapped, 0 at cylinder 1's firing TDC");
    OMEGA = real("omega").output().no_feedthrough().unit("rad/s").describe("Crank speed");
    KINETIC_ENERGY = real("kinetic_energy").output().no_feedthrough().unit("J").describe("Kinetic energy of all bodies");
    POTENTIAL_ENERGY = real("potential_energy").output().no_feedthrough().unit("J").describe("Potential energy of gravity and, with crankshaft_bending, the beam's strain, and with torsion_coupling = coupled the twist's (kinetic_energy + potential_energy - sum of work_* is constant)");
    LOAD_TORQUE_APPLIED = real("load_torque_applied").output().no_feedthrough().unit("N.m").describe("Resisting load torque at the current speed");
    WORK_GAS = real("work_gas").output().no_feedthrough().unit("J").describe("Work of the gas forces on all pistons since instantiation");
    WORK_LOAD = real("work_load").output().no_feedthrough().unit("J").describe("Work of the load torque since instantiation; negative when it absorbs");
    WORK_MB = real("work_mb").output().no_feedthrough().unit("J").describe("Work of all main bearings' force and torque inputs since instantiation");
    WORK_SKIRT = real("work_skirt").output().no_feedthrough().unit("J").describe("Work of the skirt forces and skirt friction on all pistons since instantiation");
    WORK_RING = real("work_ring").output().no_feedthrough().unit("J").describe("Work of the ring friction on all pistons since instantiation");
    WORK_DRIVE = real("work_drive").output().no_feedthrough().unit("J").describe("Work of the speed control (prescribed_speed), else 0");
    INTERNAL_STEPS = real("internal_steps").output().no_feedthrough().describe("Internal integrator steps in the last macro step");
    SHAKING_FX = real("shaking_fx").output().unit("N").describe("Shaking force on the block, X: the inertia force -sum m a of all moving bodies (gas forces cancel in the block; weight excluded)");
    SHAKING_FY = real("shaking_fy").output().unit("N").describe("Shaking force on the block, Y (vertical)");
    SHAKING_MX = real("shaking_mx").output().unit("N.m").describe("Shaking moment on the block about X (pitch) at the crank axis midway between the outer main bearings");
    SHAKING_MY = real("shaking_my").output().unit("N.m").describe("Shaking moment on the block about Y (yaw), same point");
    SHAKING_MZ = real("shaking_mz").output().unit("N.m").describe("Shaking moment on the block about Z (roll), same point");
    DRIVE_TORQUE = real("drive_torque").output().unit("N.m").describe("Torque of the speed control (prescribed_speed), else 0");
    CYLINDERS = integer("cylinders").parameter().start_int(4).describe("Number of cylinders, 1 to 6 (main bearings: cylinders + 1)");
    FIRING_ORDER = string("firing_order").parameter().start_str("1-3-4-2").describe("Cylinder numbers in firing order, e.g. 1-3-4-2; cylinder k-th in it fires at (k - 1) 720 / cylinders deg");
    THROW_ANGLE_1 = real("throw_angle_1").parameter().start(0.0).unit("rad").describe("Throw angle of cylinder 1 (cylinder at TDC when theta equals it); must fit the firing order mod 2 pi");
    THROW_ANGLE_2 = real("throw_angle_2").parameter().start(std::f64::consts::PI).unit("rad").describe("Throw angle of cylinder 2");
    THROW_ANGLE_3 = real("throw_angle_3").parameter().start(std::f64::consts::PI).unit("rad").describe("Throw angle of cylinder 3");
    THROW_ANGLE_4 = real("throw_angle_4").parameter().start(0.0).unit("rad").describe("Throw angle of cylinder 4");
    THROW_ANGLE_5 = real("throw_angle_5").parameter().start(0.0).unit("rad").describe("Throw angle of cylinder 5");
    THROW_ANGLE_6 = real("throw_angle_6").parameter().start(0.0).unit("rad").describe("Throw angle of cylinder 6");
    CYLINDER_SPACING = real("cylinder_spacing").parameter().start(e6_data::inline::THROW_PITCH).unit("m").describe("Distance between neighbouring throws and main bearings (assumed: the E6 bearing span)");
    MB1_Z = real("mb1_z").parameter().start(e6_data::layout::MB1_Z).unit("m").describe("Front main bearing along Z from throw 1");
    FLYWHEEL_Z = real("flywheel_z").parameter().start(e6_data::layout::FLYWHEEL_Z).unit("m").describe("Flywheel centre along Z beyond the last throw");
    CRANK_RADIUS = real("crank_radius").parameter().start(e6_data::engine::CRANK_RADIUS).unit("m").describe("Crank radius");
    CONROD_LENGTH = real("conrod_length").parameter().start(e6_data::engine::CONROD_LENGTH).unit("m").describe("Connecting rod length centre to centre");
    CRANK_OFFSET = real("crank_offset").parameter().start(e6_data::engine::CRANK_OFFSET).unit("m").describe("Crank axis offset towards the major thrust side");
    SPEED_INITIAL = real("speed_initial").parameter().start(e6_data::engine::SPEED).unit("rad/s").describe("Initial crank speed");
    THETA_INITIAL = real("theta_initial").parameter().start(0.0).unit("rad").describe("Initial crank angle");
    LOAD_TORQUE = real("load_torque").parameter().start(0.0).unit("N.m").describe("Constant resisting load torque (when load_table_file is empty)");
    LOAD_TABLE_FILE = string("load_table_file").parameter().start_str("").describe("CSV of omega [rad/s], resisting torque [N m] (Akima); empty = constant");
    GRAVITY = boolean("gravity").parameter().start_bool(true).describe("Gravity along -Y on or off");
    GRAVITY_ACCELERATION = real("gravity_acceleration").parameter().start(e6_data::engine::GRAVITY).unit("m/s2").describe("Gravitational acceleration");
    PISTON_MASS = real("piston_mass").parameter().start(e6_data::inertia::PISTON_MASS).unit("kg").describe("Piston mass, each cylinder");
    PISTON_INERTIA = real("piston_inertia").parameter().start(e6_data::inertia::PISTON_INERTIA[2]).unit("kg.m2").describe("Piston inertia about the pin axis");
    PISTON_COM_ABOVE_PIN = real("piston_com_above_pin").parameter().start(e6_data::layout::PISTON_COM_ABOVE_PIN).unit("m").describe("Piston centre of mass above the pin");
    SKIRT_TOP_ABOVE_PIN = real("skirt_top_above_pin").parameter().start(e6_data::layout::SKIRT_TOP_ABOVE_PIN).unit("m").describe("Top skirt edge above the pin");
    SKIRT_BOTTOM_BELOW_PIN = real("skirt_bottom_below_pin").parameter().start(e6_data::layout::SKIRT_BOTTOM_BELOW_PIN).unit("m").describe("Bottom skirt edge below the pin");
    CONROD_MASS = real("conrod_mass").parameter().start(e6_data::inertia::CONROD_MASS).unit("kg").describe("Connecting rod mass, each cylinder");
    CONROD_INERTIA = real("conrod_inertia").parameter().start(e6_data::inertia::CONROD_IZZ_COM).unit("kg.m2").describe("Connecting rod inertia about Z through its centre of mass");
    CONROD_COM_FROM_BIG_END = real("conrod_com_from_big_end").parameter().start(e6_data::inertia::CONROD_COM_FROM_BIG_END).unit("m").describe("Conrod centre of mass from the big end");
    CRANKSHAFT_MASS = real("crankshaft_mass").parameter().start(e6_data::inertia::CRANKSHAFT_MASS).unit("kg").describe("Crankshaft mass per throw (each throw one E6 crankshaft)");
    CRANKSHAFT_IXX = real("crankshaft_ixx").parameter().start(e6_data::inertia::CRANKSHAFT_INERTIA_COM[0]).unit("kg.m2").describe("Crankshaft segment principal inertia about its centre of mass, x of its throw frame");
    CRANKSHAFT_IYY = real("crankshaft_iyy").parameter().start(e6_data::inertia::CRANKSHAFT_INERTIA_COM[1]).unit("kg.m2").describe("Crankshaft segment inertia, y (throw direction)");
    CRANKSHAFT_IZZ = real("crankshaft_izz").parameter().start(e6_data::inertia::CRANKSHAFT_INERTIA_COM[2]).unit("kg.m2").describe("Crankshaft segment inertia, z");
    CRANKSHAFT_COM_Y = real("crankshaft_com_y").parameter().start(e6_data::inertia::CRANKSHAFT_COM[1]).unit("m").describe("Crankshaft segment centre of mass along its throw (E6 -6.80 mm, towards the counterweights)");
    FLYWHEEL_MASS = real("flywheel_mass").parameter().start(e6_data::inertia::FLYWHEEL_MASS).unit("kg").describe("Flywheel mass");
    FLYWHEEL_IXX = real("flywheel_ixx").parameter().start(e6_data::inertia::FLYWHEEL_INERTIA[0]).unit("kg.m2").describe("Flywheel inertia, x");
    FLYWHEEL_IYY = real("flywheel_iyy").parameter().start(e6_data::inertia::FLYWHEEL_INERTIA[1]).unit("kg.m2").describe("Flywheel inertia, y");
    FLYWHEEL_IZZ = real("flywheel_izz").parameter().start(e6_data::inertia::FLYWHEEL_INERTIA[2]).unit("kg.m2").describe("Flywheel inertia about the axis");
    IDEAL_BEARINGS = boolean("ideal_bearings").parameter().start_bool(false).describe("Main bearings as ideal revolute joints");
    IDEAL_PISTON_GUIDE = boolean("ideal_piston_guide").parameter().start_bool(false).describe("Pistons on ideal prismatic guides");
    PRESCRIBED_SPEED = boolean("prescribed_speed").parameter().start_bool(false).describe("Crank held at speed_initial (validation)");
    RTOL = real("rtol").parameter().start(1e-6).describe("Relative tolerance of the internal integration");
    ATOL_POSITION = real("atol_position").parameter().start(1e-10).unit("m").describe("Absolute tolerance on coordinates (m or rad)");
    ATOL_VELOCITY = real("atol_velocity").parameter().start(1e-6).unit("m/s").describe("Absolute tolerance on velocities (m/s or rad/s)");
    MAX_INTERNAL_STEPS = integer("max_internal_steps").parameter().start_int(100000).describe("Most internal steps per macro step before the step is discarded");
    TWIST = real("twist").output().no_feedthrough().unit("rad").describe("Torsional twist of the front throw against the flywheel (+: front ahead); superposed on the rigid rotation, or with torsion_coupling = coupled the front throw's twist coordinate");
    TWIST_RATE = real("twist_rate").output().no_feedthrough().unit("rad/s").describe("Rate of the front throw's twist against the flywheel");
    DAMPER_TWIST = real("damper_twist").output().no_feedthrough().unit("rad").describe("Twist of the torsional damper's ring against the front throw (0 without damper)");
    TORSION_ENERGY = real("torsion_energy").output().no_feedthrough().unit("J").describe("Kinetic and elastic energy of the twist (superposed); with torsion_coupling = coupled the chain's strain energy, part of potential_energy");
    TORSION_WORK = real("torsion_work").output().no_feedthrough().unit("J").describe("Work of the throws' torques on the twist since instantiation (torsion_energy without damping); with torsion_coupling = coupled, work_torsion");
    THROW_TWISTS: ThrowTwists = throw_twists();
    SHEAR_MODULUS = real("shear_modulus").parameter().start(e6_data::inline::torsion::SHEAR_MODULUS).unit("Pa").describe("Shear modulus of the crankshaft steel (torsion)");
    JOURNAL_DIAMETER = real("journal_diameter").parameter().start(e6_data::inline::torsion::JOURNAL_DIAMETER).unit("m").describe("Main journal diameter (torsion and bending)");
    PIN_DIAMETER = real("pin_diameter").parameter().start(e6_data::inline::torsion::PIN_DIAMETER).unit("m").describe("Crank pin diameter (torsion and bending)");
    PIN_LENGTH = real("pin_length").parameter().start(e6_data::inline::torsion::PIN_LENGTH).unit("m").describe("Crank pin length between the webs (torsion and bending)");
    WEB_THICKNESS = real("web_thickness").parameter().start(e6_data::inline::torsion::WEB_THICKNESS).unit("m").describe("Crank web thickness, axial (torsion and bending)");
    WEB_WIDTH = real("web_width").parameter().start(e6_data::inline::torsion::WEB_WIDTH).unit("m").describe("Crank web width normal to the throw (torsion and bending)");
    TORSION_DAMPING_RATIO = real("torsion_damping_ratio").parameter().start(e6_data::inline::torsion::DAMPING_RATIO).describe("Damping ratio of the first torsional mode without damper (stiffness-proportional)");
    DAMPER_INERTIA = real("damper_inertia").parameter().start(0.0).unit("kg.m2").describe("Inertia of the torsional damper's ring at the front throw; 0 = no damper");
    DAMPER_OPTIMAL = boolean("damper_optimal").parameter().start_bool(true).describe("Tune the damper to Den Hartog's optimum for the first mode (else damper_stiffness and damper_damping)");
    DAMPER_STIFFNESS = real("damper_stiffness").parameter().start(0.0).unit("N.m/rad").describe("Damper spring stiffness when damper_optimal is false");
    DAMPER_DAMPING = real("damper_damping").parameter().start(0.0).unit("N.m.s/rad").describe("Damper dashpot when damper_optimal is false");
    CRANKSHAFT_BENDING = boolean("crankshaft_bending").parameter().start_bool(false).describe("Couple the crankshaft's bending across the throws into the dynamics: the interior journals' deflections as coordinates, the throw's journal, pin and web sections as a beam (docs/model.md section 4.10); false = rigid crank body");
    YOUNGS_MODULUS = real("youngs_modulus").parameter().start(e6_data::inline::bending::YOUNGS_MODULUS).unit("Pa").describe("Young's modulus of the crankshaft steel (bending)");
    WEB_DEPTH = real("web_depth").parameter().start(e6_data::inline::bending::WEB_DEPTH).unit("m").describe("Crank web depth along the throw (bending; at least the crank radius)");
    BENDING_ENERGY = real("bending_energy").output().no_feedthrough().unit("J").describe("Strain energy of the crankshaft's bending (0 without crankshaft_bending; part of potential_energy)");
    // the floating big ends (docs/model.md section 4.8): declared last so that the value
    // references of everything above stay as they were
    IDEAL_BIG_END = boolean("ideal_big_end").parameter().start_bool(true).describe("Big ends as ideal revolute joints; false: every crank pin floats in its big-end clearance under be_fx_<c>, be_fy_<c>, be_torque_<c>");
    WORK_BE = real("work_be").output().no_feedthrough().unit("J").describe("Work of all big-end bearings' force and torque inputs on crank pins and rods since instantiation (0 with ideal_big_end)");
    BE_1: BeVars = be_vars(1);
    BE_2: BeVars = be_vars(2);
    BE_3: BeVars = be_vars(3);
    BE_4: BeVars = be_vars(4);
    BE_5: BeVars = be_vars(5);
    BE_6: BeVars = be_vars(6);
    // the flywheel's tilt (docs/model.md section 4.10): declared after the big ends, so
    // that the value references of everything above stay as they were
    FLYWHEEL_TILT = boolean("flywheel_tilt").parameter().start_bool(true).describe("With crankshaft_bending: the flywheel's slope on its overhang as two more coordinates, with its diametral inertia and the gyroscopic moment of its spin (docs/model.md section 4.10); false: the slope condensed out statically (the coupling without the tilt)");
    FLYWHEEL_SLOPE_X = real("flywheel_slope_x").output().no_feedthrough().unit("rad").describe("The flywheel's slope dx/dz relative to the line through the outer journals (a turn about +Y; 0 without crankshaft_bending and flywheel_tilt)");
    FLYWHEEL_SLOPE_Y = real("flywheel_slope_y").output().no_feedthrough().unit("rad").describe("The flywheel's slope dy/dz relative to the line through the outer journals (a turn about -X)");
    // the coupled torsion (docs/model.md section 4.9): declared after the tilt, so that the value
    // references of everything above stay as they were
    TORSION_COUPLING = string("torsion_coupling").parameter().start_str("superposed").describe("How the crankshaft's twist meets the crank train: superposed (the lumped chain forced one way by the rigid motion, no feedback) or coupled (each throw's twist a coordinate of the crank train's own dynamics: pins, bearings, skirts, rings and combustion see each throw's own angle)");
    WORK_TORSION = real("work_torsion").output().no_feedthrough().unit("J").describe("Work of the coupled torsion's damping (shaft and damper dashpot) since instantiation; 0 with torsion_coupling = superposed");
}

/// The value references of the per-throw twist outputs `throw_twist_<c>`.
pub struct ThrowTwists(pub [Vr; MAX_CYLINDERS]);

impl ThrowTwists {
    pub const WIDTH: u32 = MAX_CYLINDERS as u32;
    pub const fn at(first: u32) -> ThrowTwists {
        ThrowTwists(consecutive(first))
    }
}

fn throw_twists() -> Vec<VarSpec> {
    (1..=MAX_CYLINDERS).map(|c| real(&format!("throw_twist_{c}")).output().no_feedthrough().unit("rad").describe(&format!("Cylinder {c}: torsional twist of its throw against the flywheel (0 for absent cylinders)"))).collect()
}

const CYLS: [CylVars; MAX_CYLINDERS] = [CYL_1, CYL_2, CYL_3, CYL_4, CYL_5, CYL_6];
const MBS: [MbVars; MAX_BEARINGS] = [MB_1, MB_2, MB_3, MB_4, MB_5, MB_6, MB_7];
const BES: [BeVars; MAX_CYLINDERS] = [BE_1, BE_2, BE_3, BE_4, BE_5, BE_6];
const THROW_ANGLES: [Vr; MAX_CYLINDERS] = [THROW_ANGLE_1, THROW_ANGLE_2, THROW_ANGLE_3, THROW_ANGLE_4, THROW_ANGLE_5, THROW_ANGLE_6];

/// The input value references in [`InlineLoads::from_array`] order.
fn inputs() -> [Vr; N_INPUTS] {
    let mut a = [Vr(0); N_INPUTS];
    for (c, cv) in CYLS.iter().enumerate() {
        a[7 * c..7 * c + 7].copy_from_slice(&cv.inputs);
    }
    for (j, mv) in MBS.iter().enumerate() {
        a[7 * MAX_CYLINDERS + 3 * j..7 * MAX_CYLINDERS + 3 * j + 3].copy_from_slice(&mv.inputs);
    }
    for (c, bv) in BES.iter().enumerate() {
        a[big_end_input(c)..big_end_input(c) + 3].copy_from_slice(&bv.inputs);
    }
    a
}

/// The firing order text `1-3-4-2` as cylinder numbers.
pub fn parse_firing_order(text: &str) -> Result<Vec<usize>, UnitError> {
    text.split(['-', ',', ' ']).filter(|s| !s.is_empty()).map(|s| s.trim().parse::<usize>().map_err(|_| UnitError::parameter("firing_order", text, "must be cylinder numbers joined by '-', e.g. 1-3-4-2"))).collect()
}

/// The engine from the store (validated by [`Inline::validate`] at instantiation).
pub fn engine_from_store(s: &Store, ctx: &Ctx) -> Result<Inline, UnitError> {
    let load = crank_train::load_from_store(s, ctx, LOAD_TABLE_FILE, LOAD_TORQUE)?;
    let cylinders = s.integer(CYLINDERS);
    if !(1..=MAX_CYLINDERS as i32).contains(&cylinders) {
        return Err(UnitError::parameter("cylinders", cylinders, &format!("must be 1 to {MAX_CYLINDERS}")));
    }
    let mut base = Params::e6();
    base.crank_radius = s.real(CRANK_RADIUS);
    base.conrod_length = s.real(CONROD_LENGTH);
    base.crank_offset = s.real(CRANK_OFFSET);
    base.piston_mass = s.real(PISTON_MASS);
    base.piston_inertia = s.real(PISTON_INERTIA);
    base.piston_com_above_pin = s.real(PISTON_COM_ABOVE_PIN);
    base.skirt_top_above_pin = s.real(SKIRT_TOP_ABOVE_PIN);
    base.skirt_bottom_below_pin = s.real(SKIRT_BOTTOM_BELOW_PIN);
    base.conrod_mass = s.real(CONROD_MASS);
    base.conrod_inertia = s.real(CONROD_INERTIA);
    base.conrod_com_from_big_end = s.real(CONROD_COM_FROM_BIG_END);
    base.crankshaft_mass = s.real(CRANKSHAFT_MASS);
    base.crankshaft_inertia = [s.real(CRANKSHAFT_IXX), s.real(CRANKSHAFT_IYY), s.real(CRANKSHAFT_IZZ)];
    base.crankshaft_com = [0.0, s.real(CRANKSHAFT_COM_Y), 0.0];
    base.flywheel_mass = s.real(FLYWHEEL_MASS);
    base.flywheel_inertia = [s.real(FLYWHEEL_IXX), s.real(FLYWHEEL_IYY), s.real(FLYWHEEL_IZZ)];
    base.flywheel_z = s.real(FLYWHEEL_Z);
    base.mb1_z = s.real(MB1_Z);
    base.gravity = if s.boolean(GRAVITY) { s.real(GRAVITY_ACCELERATION) } else { 0.0 };
    base.ideal_bearings = s.boolean(IDEAL_BEARINGS);
    base.ideal_piston_guide = s.boolean(IDEAL_PISTON_GUIDE);
    base.prescribed_speed = s.boolean(PRESCRIBED_SPEED);
    base.ideal_big_end = s.boolean(IDEAL_BIG_END);
    base.theta_initial = s.real(THETA_INITIAL);
    base.speed_initial = s.real(SPEED_INITIAL);
    base.load = load;
    Ok(Inline {
        cylinders: cylinders as usize,
        throw_angles: THROW_ANGLES.map(|vr| s.real(vr)),
        firing_order: parse_firing_order(s.string(FIRING_ORDER))?,
        spacing: s.real(CYLINDER_SPACING),
        base,
        torsion: torsion_from_store(s)?,
        bending: s.boolean(CRANKSHAFT_BENDING).then(|| BendingData { youngs_modulus: s.real(YOUNGS_MODULUS), web_depth: s.real(WEB_DEPTH), flywheel_tilt: s.boolean(FLYWHEEL_TILT) }),
    })
}

fn torsion_from_store(s: &Store) -> Result<TorsionData, UnitError> {
    let j_d = s.real(DAMPER_INERTIA);
    let optimal = s.boolean(DAMPER_OPTIMAL);
    let coupling = match s.string(TORSION_COUPLING).trim() {
        "superposed" => TorsionCoupling::Superposed,
        "coupled" => TorsionCoupling::Coupled,
        other => return Err(UnitError::parameter("torsion_coupling", other, "must be `superposed` or `coupled`")),
    };
    Ok(TorsionData {
        shear_modulus: s.real(SHEAR_MODULUS),
        journal_diameter: s.real(JOURNAL_DIAMETER),
        pin_diameter: s.real(PIN_DIAMETER),
        pin_length: s.real(PIN_LENGTH),
        web_thickness: s.real(WEB_THICKNESS),
        web_width: s.real(WEB_WIDTH),
        damping_ratio: s.real(TORSION_DAMPING_RATIO),
        damper: (j_d != 0.0).then(|| Damper { inertia: j_d, stiffness: (!optimal).then(|| s.real(DAMPER_STIFFNESS)), damping: (!optimal).then(|| s.real(DAMPER_DAMPING)) }),
        coupling,
    })
}

fn tolerances(s: &Store) -> Result<Tolerances, UnitError> {
    crank_train::tolerances_from(s, [RTOL, ATOL_POSITION, ATOL_VELOCITY, MAX_INTERNAL_STEPS])
}

fn partials(s: &Store) -> InlinePartials {
    InlinePartials { mb: MBS.map(|m| m.partials.map(|a| a.map(|vr| s.real(vr)))), skirt: CYLS.map(|c| c.partials.map(|f| f.map(|vr| s.real(vr)))), be: BES.map(|b| b.partials.map(|a| a.map(|vr| s.real(vr)))) }
}

fn write_outputs(o: &phys::InlineOutputs, steps: u32, store: &mut Store) {
    for (c, cv) in CYLS.iter().enumerate() {
        let y = &o.cyl[c];
        let vals = [y.theta, y.piston_y, y.piston_s, y.piston_v, y.piston_a_kinematic, y.e_top, y.e_bot, y.de_top, y.de_bot, y.tilt, y.piston_a];
        for (vr, x) in cv.outputs.iter().zip(vals) {
            store.set_real(*vr, x);
        }
    }
    for (c, bv) in BES.iter().enumerate() {
        let y = &o.cyl[c];
        let vals = [y.big_end[0], y.big_end[1], y.big_end_v[0], y.big_end_v[1], y.big_end_omega];
        for (vr, x) in bv.outputs.iter().zip(vals) {
            store.set_real(*vr, x);
        }
    }
    for (vr, x) in THROW_TWISTS.0.iter().zip(o.throw_twist) {
        store.set_real(*vr, x);
    }
    for (j, mv) in MBS.iter().enumerate() {
        let vals = [o.mb[j][0], o.mb[j][1], o.mb_v[j][0], o.mb_v[j][1]];
        for (vr, x) in mv.outputs.iter().zip(vals) {
            store.set_real(*vr, x);
        }
    }
    for (vr, x) in [
        (THETA, o.theta),
        (OMEGA, o.omega),
        (KINETIC_ENERGY, o.kinetic_energy),
        (POTENTIAL_ENERGY, o.potential_energy),
        (LOAD_TORQUE_APPLIED, o.load_torque),
        (WORK_GAS, o.work[phys::W_GAS]),
        (WORK_LOAD, o.work[phys::W_LOAD]),
        (WORK_MB, o.work[phys::W_MB]),
        (WORK_SKIRT, o.work[phys::W_SKIRT]),
        (WORK_RING, o.work[phys::W_RING]),
        (WORK_DRIVE, o.work[phys::W_DRIVE]),
        (WORK_BE, o.work[phys::W_BE]),
        (WORK_TORSION, o.work[phys::W_TORSION]),
        (INTERNAL_STEPS, steps as f64),
        (SHAKING_FX, o.shaking_force[0]),
        (SHAKING_FY, o.shaking_force[1]),
        (SHAKING_MX, o.shaking_moment[0]),
        (SHAKING_MY, o.shaking_moment[1]),
        (SHAKING_MZ, o.shaking_moment[2]),
        (DRIVE_TORQUE, o.drive_torque),
        (TWIST, o.twist),
        (TWIST_RATE, o.twist_rate),
        (DAMPER_TWIST, o.damper_twist),
        (TORSION_ENERGY, o.torsion_energy),
        (TORSION_WORK, o.torsion_work),
        (BENDING_ENERGY, o.bending_energy),
        (FLYWHEEL_SLOPE_X, o.flywheel_slope[0]),
        (FLYWHEEL_SLOPE_Y, o.flywheel_slope[1]),
    ] {
        store.set_real(vr, x);
    }
}

/// The inline crank-train unit: its whole state.
///
/// `Clone` is written out for [`Clone::clone_from`]: the FMI shell overwrites
/// the FMU state it saves before every macro step with `clone_from`, and a
/// derived `clone_from` clones anew (every `Vec` of the torsion chain and its
/// state reallocated: 0.3-0.8 us of the crank train's 1 us save, measured).
/// [`copy_train_into`] copies field by field into the buffers already there.
#[derive(Debug, Serialize, Deserialize)]
pub struct InlineCrankTrainUnit {
    pub sim: InlineTrain,
    /// What a step from the current state needs first, from the last `compute_outputs`,
    /// with the exact inputs (bits) it was for: the next step's start when the step starts
    /// from those inputs ([`InlineTrain::outputs_and_step_start`]; a cache, never a result
    /// of its own: dropped by every step, absent in a serialized state).
    #[serde(skip)]
    step_start: Option<([u64; N_INPUTS], StepStart)>,
}

impl Clone for InlineCrankTrainUnit {
    fn clone(&self) -> Self {
        InlineCrankTrainUnit { sim: self.sim.clone(), step_start: self.step_start.clone() }
    }

    fn clone_from(&mut self, src: &Self) {
        copy_train_into(&mut self.sim, &src.sim);
        self.step_start.clone_from(&src.step_start);
    }
}

/// `*dst = src.clone()` bit for bit, reusing `dst`'s allocations (the torsion
/// chain's matrices and state vectors, the firing order). Every field is named
/// (destructured), so a field added to the physics' structs fails to compile
/// here instead of going uncopied.
pub fn copy_train_into(dst: &mut InlineTrain, src: &InlineTrain) {
    let InlineTrain { engine, body, q, v, integrator, tol, lin, work, torsion, twist, state_cache: _ } = src;
    // a cache of the state `dst` had (or of none): dropped, as a clone drops it (the next
    // output evaluation computes the kinematics of the state copied in; the same bits)
    dst.state_cache.clear();
    let Inline { cylinders, throw_angles, firing_order, spacing, base, torsion: torsion_data, bending } = engine;
    dst.engine.cylinders = *cylinders;
    dst.engine.throw_angles = *throw_angles;
    dst.engine.firing_order.clone_from(firing_order);
    dst.engine.spacing = *spacing;
    dst.engine.base.clone_from(base);
    dst.engine.torsion.clone_from(torsion_data);
    dst.engine.bending.clone_from(bending);
    dst.body.clone_from(body);
    dst.q = *q;
    dst.v = *v;
    dst.integrator.clone_from(integrator);
    dst.tol.clone_from(tol);
    dst.lin = *lin;
    dst.work = *work;
    let Torsion { inertia, k, c, throws, omega } = torsion;
    dst.torsion.inertia.clone_from(inertia);
    dst.torsion.k.clone_from(k);
    dst.torsion.c.clone_from(c);
    dst.torsion.throws = *throws;
    dst.torsion.omega.clone_from(omega);
    let TorsionState { phi, dphi, work: twist_work } = twist;
    dst.twist.phi.clone_from(phi);
    dst.twist.dphi.clone_from(dphi);
    dst.twist.work = *twist_work;
}

impl Unit for InlineCrankTrainUnit {
    fn spec() -> ModelSpec {
        let mut spec = ModelSpec::new(
            "crank_train_inline",
            env!("CARGO_CRATE_NAME"),
            "Inline crank train of 1 to 6 E6 cylinders: pistons with secondary motion, connecting rods, one crankshaft-flywheel body floating in cylinders + 1 main bearings",
            variables(),
        );
        spec.capabilities.can_interpolate_inputs = true;
        spec.capabilities.max_output_derivative_order = 0;
        spec
    }

    fn new(store: &Store, ctx: &mut Ctx) -> Result<Self, UnitError> {
        let engine = engine_from_store(store, ctx)?;
        engine.validate().map_err(|e| UnitError::parameter(&e.parameter, if e.value.is_nan() { store.string(FIRING_ORDER).to_string() } else { e.value.to_string() }, &e.reason))?;
        let sim = InlineTrain::new(engine, tolerances(store)?).map_err(UnitError::Other)?;
        Ok(InlineCrankTrainUnit { sim, step_start: None })
    }

    fn compute_outputs(&mut self, _time: f64, store: &mut Store, _ctx: &mut Ctx) -> Result<(), UnitError> {
        let values = inputs().map(|vr| store.real(vr));
        let (o, start) = self.sim.outputs_and_step_start(&InlineLoads::from_array(&values), &Default::default()).map_err(UnitError::Other)?;
        self.step_start = Some((values.map(f64::to_bits), start));
        write_outputs(&o, self.sim.integrator.stats.steps, store);
        Ok(())
    }

    fn do_step(&mut self, time: f64, h: f64, store: &mut Store, _ctx: &mut Ctx) -> Result<StepOutcome, UnitError> {
        let vrs = inputs();
        let path = InlinePath { value: vrs.map(|vr| store.real(vr)), derivatives: vrs.map(|vr| [1, 2, 3].map(|k| store.input_derivative(vr, k))) };
        // the step's start from the outputs read at these very inputs, if they were
        let inputs_at_start = path.array_at(0.0).map(f64::to_bits);
        let start = self.step_start.take().and_then(|(at, s)| (at == inputs_at_start).then_some(s));
        // about the kinematics of that evaluation (the current ones: no second evaluation)
        self.sim.set_linearisation_from(&partials(store), start.as_ref()).map_err(UnitError::Other)?;
        // the outputs at the step's end come with the step (the evaluation the torsion's
        // forcing at the end needs anyway: `outputs(&path.at(h), &self.sim.lin)` bit for bit)
        let o = match self.sim.step_from(h, &path, start) {
            Ok(o) => o,
            Err(e) => return Ok(StepOutcome::Discard(format!("crank_train_inline: step {h:e} s at t = {time:e} s: {e}"))),
        };
        // a floating big end without a bearing that holds it: a bad set-up, not a step to retry
        if let Some(why) = self.sim.big_end_escaped() {
            return Err(UnitError::Other(format!("crank_train_inline: at t = {:e} s: {why}", time + h)));
        }
        write_outputs(&o, self.sim.integrator.stats.steps, store);
        Ok(StepOutcome::Completed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_export::testing::{check_spec, Harness};

    #[test]
    fn declaration_is_valid_and_numbers_cylinders_and_bearings() {
        let spec = InlineCrankTrainUnit::spec();
        check_spec(&spec).unwrap();
        for name in ["f_gas_1", "f_gas_4", "theta_3", "piston_s_6", "mb5_fx", "mb7_y", "skirt_f_ba_2__d_piston_de_bot_2", "mb3_fy__d_mb3_vx", "shaking_fy", "twist", "throw_twist_4", "damper_inertia", "crankshaft_bending", "youngs_modulus", "web_depth", "bending_energy", "ideal_big_end", "work_be", "be_fx_1", "be_torque_6", "be_fy_2__d_be_vx_2", "be_x_3", "be_omega_4", "flywheel_tilt", "flywheel_slope_x", "flywheel_slope_y"] {
            assert!(spec.find(name).is_some(), "{name}");
        }
        assert_eq!(spec.variables[CYL_2.inputs[0].index()].name, "f_gas_2");
        assert_eq!(spec.variables[MB_4.outputs[1].index()].name, "mb4_y");
        assert_eq!(spec.variables[CYL_3.partials[1][2].index()].name, "skirt_f_ta_3__d_piston_de_top_3");
        assert_eq!(spec.variables[THROW_TWISTS.0[5].index()].name, "throw_twist_6");
        assert_eq!(spec.variables[BE_3.inputs[2].index()].name, "be_torque_3");
        assert_eq!(spec.variables[BE_2.partials[1][3].index()].name, "be_fy_2__d_be_vy_2");
        assert_eq!(spec.variables[BE_5.outputs[4].index()].name, "be_omega_5");
        // the big ends' variables come after every other but the flywheel's tilt and the
        // coupled torsion's, which come last (the value references of the rest are those before they existed)
        let first = spec.variables.iter().position(|v| v.name == "ideal_big_end").unwrap();
        let tilt = spec.variables.iter().position(|v| v.name == "flywheel_tilt").unwrap();
        assert!(spec.variables[first..tilt].iter().all(|v| v.name.starts_with("be_") || v.name == "ideal_big_end" || v.name == "work_be"));
        assert!(spec.variables[tilt..tilt + 3].iter().all(|v| v.name.starts_with("flywheel_")));
        // then the coupled torsion's two, last
        assert!(spec.variables[tilt + 3..].iter().map(|v| v.name.as_str()).eq(["torsion_coupling", "work_torsion"]));
    }

    #[test]
    fn a_floating_big_end_without_its_bearing_stops_the_run_naming_the_cylinder() {
        // ideal_big_end = false and nothing on be_fx_<c>, be_fy_<c>: the pins leave their
        // eyes; once one is 1 mm out the unit fails (not a step to retry) naming a cylinder
        // and the inputs to connect; with ideal big ends the same run goes on
        let set = |ideal: bool| {
            move |s: &mut Store| {
                s.set_boolean(IDEAL_BIG_END, ideal);
                s.set_boolean(IDEAL_BEARINGS, true);
                s.set_boolean(IDEAL_PISTON_GUIDE, true);
            }
        };
        let mut h = Harness::<InlineCrankTrainUnit>::new(set(false)).unwrap();
        let err = (0..100).find_map(|_| h.step(1e-4).err()).expect("the pins escaped");
        let text = err.to_string();
        assert!(text.contains("big-end eye centre") && text.contains("cylinder ") && text.contains("be_fx_"), "{text}");
        let mut h = Harness::<InlineCrankTrainUnit>::new(set(true)).unwrap();
        for _ in 0..100 {
            assert!(matches!(h.step(1e-4), Ok(StepOutcome::Completed)));
        }
        // an ideal big end reports no eccentricity, and the pin's speed relative to the rod
        assert_eq!(h.store.real(BE_1.outputs[0]), 0.0);
        assert!(h.store.real(BE_1.outputs[4]) > 100.0 && h.store.real(BE_6.outputs[4]) == 0.0);
    }

    #[test]
    fn an_unknown_torsion_coupling_is_a_parameter_error_naming_it() {
        let err = Harness::<InlineCrankTrainUnit>::new(|s| s.set_string(TORSION_COUPLING, "both")).err().unwrap();
        let text = err.to_string();
        assert!(text.contains("torsion_coupling") && text.contains("both"), "{text}");
        let coupled = Harness::<InlineCrankTrainUnit>::new(|s| s.set_string(TORSION_COUPLING, "coupled")).unwrap();
        assert!(coupled.unit.sim.body.twist.is_some());
    }

    #[test]
    fn bad_torsion_parameters_are_parameter_errors() {
        for (name, edit) in [
            ("damper_inertia", Box::new(|s: &mut Store| s.set_real(DAMPER_INERTIA, -0.01)) as Box<dyn Fn(&mut Store)>),
            ("web_width", Box::new(|s: &mut Store| s.set_real(WEB_WIDTH, 0.0))),
            ("cylinder_spacing", Box::new(|s: &mut Store| s.set_real(PIN_LENGTH, 0.2))),
            ("damper_stiffness", Box::new(|s: &mut Store| {
                s.set_real(DAMPER_INERTIA, 0.01);
                s.set_boolean(DAMPER_OPTIMAL, false);
            })),
        ] {
            let err = Harness::<InlineCrankTrainUnit>::new(|s| edit(s)).err().unwrap();
            assert!(err.to_string().contains(name), "{name}: {err}");
        }
    }

    #[test]
    fn the_bending_switch_builds_the_beam_and_refuses_bad_sections_by_name() {
        // off (the default) no beam; on, the beam's coordinates free and its parameters
        // checked: a web shallower than the crank radius (55.6 mm) cannot reach the pin
        let rigid = Harness::<InlineCrankTrainUnit>::new(|_| ()).unwrap();
        assert!(rigid.unit.sim.body.bending.is_none());
        let bent = Harness::<InlineCrankTrainUnit>::new(|s| s.set_boolean(CRANKSHAFT_BENDING, true)).unwrap();
        // the interior journals, the flywheel's deflection and its slope (flywheel_tilt, the
        // default); without the tilt the slope is not a coordinate
        assert_eq!(bent.unit.sim.body.bending.as_ref().map(|b| b.coordinates()), Some(5));
        let untilted = Harness::<InlineCrankTrainUnit>::new(|s| {
            s.set_boolean(CRANKSHAFT_BENDING, true);
            s.set_boolean(FLYWHEEL_TILT, false);
        })
        .unwrap();
        assert_eq!(untilted.unit.sim.body.bending.as_ref().map(|b| b.coordinates()), Some(4));
        assert_eq!(bent.unit.sim.engine.bending.map(|b| b.web_depth), Some(e6_data::inline::bending::WEB_DEPTH));
        let err = Harness::<InlineCrankTrainUnit>::new(|s| {
            s.set_boolean(CRANKSHAFT_BENDING, true);
            s.set_real(WEB_DEPTH, 0.03);
        })
        .err()
        .unwrap();
        assert!(err.to_string().contains("web_depth"), "{err}");
        let err = Harness::<InlineCrankTrainUnit>::new(|s| {
            s.set_boolean(CRANKSHAFT_BENDING, true);
            s.set_real(YOUNGS_MODULUS, -1.0);
        })
        .err()
        .unwrap();
        assert!(err.to_string().contains("youngs_modulus"), "{err}");
    }

    /// The FMU state save overwrites a saved unit with `clone_from`
    /// ([`copy_train_into`], field by field into the buffers there): the copy must
    /// equal a fresh clone whatever the destination held, here a six-cylinder
    /// engine with a torsional damper (torsion matrices 8 x 8 against the source's
    /// 5 x 5, another firing order and load) overwritten by the four-cylinder
    /// default after 20 steps under a gas force on cylinder 1 (twist, work and
    /// integrator state nonzero).
    /// Expected: the `Debug` text of both (every number in its shortest exact
    /// form, the sign of zero included) and the next step's outputs to the bit.
    /// Caught: a field left out of the copy (the twist rates `dphi`, the
    /// torsion's stiffness `k` each tried).
    #[test]
    fn clone_from_equals_a_fresh_clone_whatever_the_destination_held() {
        let ideal = |s: &mut Store| {
            s.set_boolean(IDEAL_BEARINGS, true);
            s.set_boolean(IDEAL_PISTON_GUIDE, true);
        };
        let mut src = Harness::<InlineCrankTrainUnit>::new(|s| {
            ideal(s);
            s.set_real(CYL_1.inputs[0], 2e4);
        })
        .unwrap();
        for _ in 0..20 {
            src.step(1e-4).unwrap();
        }
        assert!(src.unit.sim.twist.dphi.iter().any(|&w| w != 0.0) && src.unit.sim.work.iter().any(|&w| w != 0.0));
        let mut dst = Harness::<InlineCrankTrainUnit>::new(|s| {
            ideal(s);
            s.set_integer(CYLINDERS, 6);
            s.set_string(FIRING_ORDER, "1-5-3-6-2-4");
            for (vr, deg) in THROW_ANGLES.iter().zip([0.0, 120.0, 240.0, 240.0, 120.0, 0.0_f64]) {
                s.set_real(*vr, deg.to_radians());
            }
            s.set_real(DAMPER_INERTIA, 0.01);
            s.set_real(LOAD_TORQUE, 20.0);
        })
        .unwrap();
        assert_ne!(dst.unit.sim.torsion.k.len(), src.unit.sim.torsion.k.len());
        dst.unit.clone_from(&src.unit);
        assert_eq!(format!("{:?}", dst.unit), format!("{:?}", src.unit.clone()));
        // and the copy steps as the source does
        dst.store.clone_from(&src.store);
        dst.time = src.time;
        src.step(1e-4).unwrap();
        dst.step(1e-4).unwrap();
        assert_eq!(dst.store, src.store);
    }

    #[test]
    fn a_bad_firing_order_is_a_parameter_error() {
        let err = Harness::<InlineCrankTrainUnit>::new(|s| s.set_string(FIRING_ORDER, "1-2-3-4")).err().unwrap();
        let text = err.to_string();
        // 1-2-3-4 puts cylinder 3 at 360 deg: its throw (180 deg) does not fit
        assert!(text.contains("throw_angle_3"), "{text}");
        let err = Harness::<InlineCrankTrainUnit>::new(|s| s.set_string(FIRING_ORDER, "1-x-4-2")).err().unwrap();
        assert!(err.to_string().contains("firing_order"), "{err}");
    }

    #[test]
    fn cylinder_outputs_follow_the_firing_order() {
        // cylinder c is at its firing TDC when theta = its firing angle: at theta = 0
        // cylinder 1 (firing) and 4 (exhaust TDC, 360 deg on) are at TDC, 2 and 3 at BDC
        let h = Harness::<InlineCrankTrainUnit>::new(|s| {
            s.set_boolean(IDEAL_BEARINGS, true);
            s.set_boolean(IDEAL_PISTON_GUIDE, true);
        })
        .unwrap();
        let stroke = 2.0 * e6_data::engine::CRANK_RADIUS;
        let s = |c: usize| h.store.real(CYLS[c].outputs[2]);
        assert!(s(0).abs() < 1e-12 && s(3).abs() < 1e-12, "{} {}", s(0), s(3));
        assert!((s(1) - stroke).abs() < 1e-12 && (s(2) - stroke).abs() < 1e-12);
        // cycle angles: 1 fires at 0, 3 at 180, 4 at 360, 2 at 540 deg
        let th = |c: usize| h.store.real(CYLS[c].outputs[0]).to_degrees();
        assert!((th(0) - 0.0).abs() < 1e-9 && (th(2) + 180.0).abs() < 1e-9 && (th(3) + 360.0).abs() < 1e-9 && (th(1) + 540.0).abs() < 1e-9);
    }
}
