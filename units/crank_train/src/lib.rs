//! # crank_train: piston - connecting rod - crankshaft - flywheel multi-body unit
//!
//! The motion-integrating unit of the E6 co-simulation: crank rotation, the
//! crankshaft-flywheel body floating on its two main bearings (journal centres
//! `mb1`, `mb2` move in X/Y, the body tilts), the piston's secondary motion
//! (lateral translation and tilt in the skirt clearance), the rod closing the
//! loop by exact kinematics; with `flexible`, the crankshaft's torsion and two
//! bending modes and the rod's swing-plane mode. Model, equations and sources:
//! docs/model.md section 4 (thesis ch. 3 and 5); the equations in code:
//! [`physics::model`], the TR-BDF2 integration: [`physics::integrator`].
//! Idealisations (`ideal_bearings`, `ideal_piston_guide`, `prescribed_speed`)
//! lock coordinates and report their reactions (`mb*_rx/ry`,
//! `piston_side_force`, `drive_torque`). Every default is an `e6_data`
//! constant ([`physics::model::Params::e6`]); inadmissible inertia data is
//! refused at instantiation, naming the parameter and the bound.
//!
//! ## Inputs and signs (docs/model.md sections 1 and 8)
//! - `f_gas` (N): gas force, positive pushing the piston along -Y (at the pin, on the piston axis).
//! - `mb1_fx, mb1_fy, mb2_fx, mb2_fy` (N): forces on the journals, global X/Y.
//! - `mb1_torque, mb2_torque` (N m): torques on the crankshaft about +Z; a
//!   friction torque opposing positive omega is **negative** (as the
//!   journal_bearing unit reports it).
//! - `skirt_f_tt, skirt_f_ta, skirt_f_bt, skirt_f_ba` (N): normal forces on
//!   the piston at the top/bottom skirt edges, positive pushing the piston
//!   away from that wall: `tt`, `bt` push towards -X, `ta`, `ba` towards +X.
//! - `skirt_friction, ring_friction` (N): axial forces on the piston along +Y.
//! - `be_fx, be_fy` (N), `be_torque` (N m): with `ideal_big_end = false`, the
//!   big-end bearing's film force on the crank pin in the **rod frame** (`x`
//!   transverse, `y` along the rod towards the small end) and its friction torque
//!   on the pin about +Z (negative against `be_omega > 0`); the rod takes the
//!   reactions. Ignored with the ideal big end (the default, the thesis model).
//! - All inputs may be passed with derivatives (`canInterpolateInputs`): the
//!   step follows the Taylor polynomial, as `Store::input_at`.
//! - `<F>__d_<k>`: interface-Jacobian partials `dF/dk` of a force input with
//!   respect to this unit's own kinematic output (docs/model.md section 4.6);
//!   start 0, and all zero means no linearisation.
//!
//! The load torque (`load_torque` constant, or the Akima table
//! `load_table_file` of `omega [rad/s], torque [N m]`) resists: it acts on the
//! crank as `-T(omega)` about +Z.
//!
//! ## Outputs
//! Kinematic outputs come from the state (`no_feedthrough`). `piston_s` is 0
//! at the geometric TDC (`theta = asin(delta/(L+r))` with an offset);
//! `piston_e_top/bot` are the lateral displacements of the skirt edges from
//! the cylinder axis, `mb*_x/y` the journal centres relative to the bushing
//! centres, `be_x/y`, `be_vx/vy`, `be_omega` the crank pin relative to the
//! big-end eye in the rod frame and the pin's speed relative to the rod, what a
//! `journal_bearing` unit takes as `x, y, vx, vy, omega` for the big end
//! (docs/model.md section 4.7; zero eccentricity with the ideal big end). Outputs that need the accelerations (`piston_a`, pin forces,
//! reactions) depend on the inputs directly. `work_*` (J) are the works of
//! the force groups since instantiation and `kinetic_energy +
//! potential_energy - sum(work_*)` stays constant (docs/model.md section 4.5).
//!
//! Architecture invariant: this file only maps FMI variables to
//! [`physics`]; the whole state is the serialisable [`CrankTrainUnit`].

#![forbid(unsafe_code)]
// `!(x > 0.0)` is deliberate throughout: a NaN must fail the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod physics;

use fmu_export::{boolean, declare_variables, integer, real, string, Ctx, ModelSpec, StepOutcome, Store, Unit, UnitError, Vr};
use physics::integrator::Tolerances;
use physics::model::{LoadPath, Loads, Params, N_LOADS};
use physics::model::Linearisation;
use physics::sim::{CrankTrain, InterfacePartials, Outputs};
use physics::table::{parse_table, LoadTorque};
use serde::{Deserialize, Serialize};

declare_variables! {
    pub fn variables;
    // inputs (docs/model.md section 8)
    F_GAS = real("f_gas").input().start(0.0).unit("N").describe("Gas force on the piston, positive along -Y");
    MB1_FX = real("mb1_fx").input().start(0.0).unit("N").describe("Front main bearing force on the journal, X");
    MB1_FY = real("mb1_fy").input().start(0.0).unit("N").describe("Front main bearing force on the journal, Y");
    MB1_TORQUE = real("mb1_torque").input().start(0.0).unit("N.m").describe("Front bearing torque on the crankshaft about +Z (friction opposing omega > 0 is negative)");
    MB2_FX = real("mb2_fx").input().start(0.0).unit("N").describe("Flywheel-end main bearing force on the journal, X");
    MB2_FY = real("mb2_fy").input().start(0.0).unit("N").describe("Flywheel-end main bearing force on the journal, Y");
    MB2_TORQUE = real("mb2_torque").input().start(0.0).unit("N.m").describe("Flywheel-end bearing torque on the crankshaft about +Z");
    SKIRT_F_TT = real("skirt_f_tt").input().start(0.0).unit("N").describe("Skirt normal force, top thrust edge (pushes the piston towards -X)");
    SKIRT_F_TA = real("skirt_f_ta").input().start(0.0).unit("N").describe("Skirt normal force, top anti-thrust edge (pushes towards +X)");
    SKIRT_F_BT = real("skirt_f_bt").input().start(0.0).unit("N").describe("Skirt normal force, bottom thrust edge (pushes towards -X)");
    SKIRT_F_BA = real("skirt_f_ba").input().start(0.0).unit("N").describe("Skirt normal force, bottom anti-thrust edge (pushes towards +X)");
    SKIRT_FRICTION = real("skirt_friction").input().start(0.0).unit("N").describe("Skirt friction on the piston along +Y");
    RING_FRICTION = real("ring_friction").input().start(0.0).unit("N").describe("Ring friction on the piston along +Y");
    // interface-Jacobian linearisation inputs: `<F>__d_<k>` is dF/dk,
    // the partial derivative of the incoming force input F with respect to this
    // unit's own outgoing kinematic output k, evaluated at the step start. Inside
    // the macro step [t0, t0 + h] the force is F_in(t) + sum_k dF/dk (k(t) - k(t0)),
    // and the partials enter the implicit solve. All zero = no linearisation.
    MB1_FX__D_MB1_X = real("mb1_fx__d_mb1_x").input().start(0.0).unit("N/m").describe("Interface Jacobian d mb1_fx / d mb1_x at the step start (0 = none; see the convention above)");
    MB1_FX__D_MB1_Y = real("mb1_fx__d_mb1_y").input().start(0.0).unit("N/m").describe("Interface Jacobian d mb1_fx / d mb1_y at the step start (0 = none; see the convention above)");
    MB1_FX__D_MB1_VX = real("mb1_fx__d_mb1_vx").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d mb1_fx / d mb1_vx at the step start (0 = none; see the convention above)");
    MB1_FX__D_MB1_VY = real("mb1_fx__d_mb1_vy").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d mb1_fx / d mb1_vy at the step start (0 = none; see the convention above)");
    MB1_FY__D_MB1_X = real("mb1_fy__d_mb1_x").input().start(0.0).unit("N/m").describe("Interface Jacobian d mb1_fy / d mb1_x at the step start (0 = none; see the convention above)");
    MB1_FY__D_MB1_Y = real("mb1_fy__d_mb1_y").input().start(0.0).unit("N/m").describe("Interface Jacobian d mb1_fy / d mb1_y at the step start (0 = none; see the convention above)");
    MB1_FY__D_MB1_VX = real("mb1_fy__d_mb1_vx").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d mb1_fy / d mb1_vx at the step start (0 = none; see the convention above)");
    MB1_FY__D_MB1_VY = real("mb1_fy__d_mb1_vy").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d mb1_fy / d mb1_vy at the step start (0 = none; see the convention above)");
    MB2_FX__D_MB2_X = real("mb2_fx__d_mb2_x").input().start(0.0).unit("N/m").describe("Interface Jacobian d mb2_fx / d mb2_x at the step start (0 = none; see the convention above)");
    MB2_FX__D_MB2_Y = real("mb2_fx__d_mb2_y").input().start(0.0).unit("N/m").describe("Interface Jacobian d mb2_fx / d mb2_y at the step start (0 = none; see the convention above)");
    MB2_FX__D_MB2_VX = real("mb2_fx__d_mb2_vx").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d mb2_fx / d mb2_vx at the step start (0 = none; see the convention above)");
    MB2_FX__D_MB2_VY = real("mb2_fx__d_mb2_vy").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d mb2_fx / d mb2_vy at the step start (0 = none; see the convention above)");
    MB2_FY__D_MB2_X = real("mb2_fy__d_mb2_x").input().start(0.0).unit("N/m").describe("Interface Jacobian d mb2_fy / d mb2_x at the step start (0 = none; see the convention above)");
    MB2_FY__D_MB2_Y = real("mb2_fy__d_mb2_y").input().start(0.0).unit("N/m").describe("Interface Jacobian d mb2_fy / d mb2_y at the step start (0 = none; see the convention above)");
    MB2_FY__D_MB2_VX = real("mb2_fy__d_mb2_vx").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d mb2_fy / d mb2_vx at the step start (0 = none; see the convention above)");
    MB2_FY__D_MB2_VY = real("mb2_fy__d_mb2_vy").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d mb2_fy / d mb2_vy at the step start (0 = none; see the convention above)");
    SKIRT_F_TT__D_PISTON_E_TOP = real("skirt_f_tt__d_piston_e_top").input().start(0.0).unit("N/m").describe("Interface Jacobian d skirt_f_tt / d piston_e_top at the step start (0 = none; see the convention above)");
    SKIRT_F_TT__D_PISTON_E_BOT = real("skirt_f_tt__d_piston_e_bot").input().start(0.0).unit("N/m").describe("Interface Jacobian d skirt_f_tt / d piston_e_bot at the step start (0 = none; see the convention above)");
    SKIRT_F_TT__D_PISTON_DE_TOP = real("skirt_f_tt__d_piston_de_top").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d skirt_f_tt / d piston_de_top at the step start (0 = none; see the convention above)");
    SKIRT_F_TT__D_PISTON_DE_BOT = real("skirt_f_tt__d_piston_de_bot").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d skirt_f_tt / d piston_de_bot at the step start (0 = none; see the convention above)");
    SKIRT_F_TA__D_PISTON_E_TOP = real("skirt_f_ta__d_piston_e_top").input().start(0.0).unit("N/m").describe("Interface Jacobian d skirt_f_ta / d piston_e_top at the step start (0 = none; see the convention above)");
    SKIRT_F_TA__D_PISTON_E_BOT = real("skirt_f_ta__d_piston_e_bot").input().start(0.0).unit("N/m").describe("Interface Jacobian d skirt_f_ta / d piston_e_bot at the step start (0 = none; see the convention above)");
    SKIRT_F_TA__D_PISTON_DE_TOP = real("skirt_f_ta__d_piston_de_top").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d skirt_f_ta / d piston_de_top at the step start (0 = none; see the convention above)");
    SKIRT_F_TA__D_PISTON_DE_BOT = real("skirt_f_ta__d_piston_de_bot").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d skirt_f_ta / d piston_de_bot at the step start (0 = none; see the convention above)");
    SKIRT_F_BT__D_PISTON_E_TOP = real("skirt_f_bt__d_piston_e_top").input().start(0.0).unit("N/m").describe("Interface Jacobian d skirt_f_bt / d piston_e_top at the step start (0 = none; see the convention above)");
    SKIRT_F_BT__D_PISTON_E_BOT = real("skirt_f_bt__d_piston_e_bot").input().start(0.0).unit("N/m").describe("Interface Jacobian d skirt_f_bt / d piston_e_bot at the step start (0 = none; see the convention above)");
    SKIRT_F_BT__D_PISTON_DE_TOP = real("skirt_f_bt__d_piston_de_top").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d skirt_f_bt / d piston_de_top at the step start (0 = none; see the convention above)");
    SKIRT_F_BT__D_PISTON_DE_BOT = real("skirt_f_bt__d_piston_de_bot").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d skirt_f_bt / d piston_de_bot at the step start (0 = none; see the convention above)");
    SKIRT_F_BA__D_PISTON_E_TOP = real("skirt_f_ba__d_piston_e_top").input().start(0.0).unit("N/m").describe("Interface Jacobian d skirt_f_ba / d piston_e_top at the step start (0 = none; see the convention above)");
    SKIRT_F_BA__D_PISTON_E_BOT = real("skirt_f_ba__d_piston_e_bot").input().start(0.0).unit("N/m").describe("Interface Jacobian d skirt_f_ba / d piston_e_bot at the step start (0 = none; see the convention above)");
    SKIRT_F_BA__D_PISTON_DE_TOP = real("skirt_f_ba__d_piston_de_top").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d skirt_f_ba / d piston_de_top at the step start (0 = none; see the convention above)");
    SKIRT_F_BA__D_PISTON_DE_BOT = real("skirt_f_ba__d_piston_de_bot").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d skirt_f_ba / d piston_de_bot at the step start (0 = none; see the convention above)");
    // outputs from the state
    THETA = real("theta").output().no_feedthrough().unit("rad").describe("Crank angle, unwrapped, 0 at firing TDC");
    OMEGA = real("omega").output().no_feedthrough().unit("rad/s").describe("Crank speed");
    PISTON_Y = real("piston_y").output().no_feedthrough().unit("m").describe("Piston pin position along Y");
    PISTON_S = real("piston_s").output().no_feedthrough().unit("m").describe("Piston distance below its TDC position");
    PISTON_V = real("piston_v").output().no_feedthrough().unit("m/s").describe("Piston axial velocity, positive towards the head");
    PISTON_A_KINEMATIC = real("piston_a_kinematic").output().no_feedthrough().unit("m/s2").describe("Piston axial acceleration of the rigid slider crank at the current crank angle and speed (no force dependence: for the ring's flank balance)");
    PISTON_E_TOP = real("piston_e_top").output().no_feedthrough().unit("m").describe("Lateral displacement of the top skirt edge, + towards major thrust");
    PISTON_E_BOT = real("piston_e_bot").output().no_feedthrough().unit("m").describe("Lateral displacement of the bottom skirt edge");
    PISTON_DE_TOP = real("piston_de_top").output().no_feedthrough().unit("m/s").describe("Lateral velocity of the top skirt edge");
    PISTON_DE_BOT = real("piston_de_bot").output().no_feedthrough().unit("m/s").describe("Lateral velocity of the bottom skirt edge");
    PISTON_TILT = real("piston_tilt").output().no_feedthrough().unit("rad").describe("Piston tilt about +Z (positive moves the top edge towards -X)");
    MB1_X = real("mb1_x").output().no_feedthrough().unit("m").describe("Front journal centre X relative to the bushing centre");
    MB1_Y = real("mb1_y").output().no_feedthrough().unit("m").describe("Front journal centre Y");
    MB1_VX = real("mb1_vx").output().no_feedthrough().unit("m/s").describe("Front journal centre velocity X");
    MB1_VY = real("mb1_vy").output().no_feedthrough().unit("m/s").describe("Front journal centre velocity Y");
    MB2_X = real("mb2_x").output().no_feedthrough().unit("m").describe("Flywheel-end journal centre X");
    MB2_Y = real("mb2_y").output().no_feedthrough().unit("m").describe("Flywheel-end journal centre Y");
    MB2_VX = real("mb2_vx").output().no_feedthrough().unit("m/s").describe("Flywheel-end journal centre velocity X");
    MB2_VY = real("mb2_vy").output().no_feedthrough().unit("m/s").describe("Flywheel-end journal centre velocity Y");
    PISTON_X = real("piston_x").output().no_feedthrough().unit("m").describe("Lateral pin displacement from the cylinder axis");
    CONROD_ANGLE = real("conrod_angle").output().no_feedthrough().unit("rad").describe("Connecting rod angle about +Z from the cylinder axis");
    FLYWHEEL_X = real("flywheel_x").output().no_feedthrough().unit("m").describe("Flywheel centre X (nodding)");
    FLYWHEEL_Y = real("flywheel_y").output().no_feedthrough().unit("m").describe("Flywheel centre Y (nodding)");
    CRANK_TILT_X = real("crank_tilt_x").output().no_feedthrough().unit("rad").describe("Crank body tilt about X");
    CRANK_TILT_Y = real("crank_tilt_y").output().no_feedthrough().unit("rad").describe("Crank body tilt about Y");
    KINETIC_ENERGY = real("kinetic_energy").output().no_feedthrough().unit("J").describe("Kinetic energy of all bodies");
    POTENTIAL_ENERGY = real("potential_energy").output().no_feedthrough().unit("J").describe("Potential energy of every conservative force: gravity, test springs, torsion spring, modal strain energy (kinetic_energy + potential_energy - sum of work_* is constant)");
    LOAD_TORQUE_APPLIED = real("load_torque_applied").output().no_feedthrough().unit("N.m").describe("Resisting load torque at the current speed");
    FLYWHEEL_OMEGA = real("flywheel_omega").output().no_feedthrough().unit("rad/s").describe("Flywheel spin rate about its axis (differs from omega by the twist rate when flexible)");
    FLYWHEEL_TWIST = real("flywheel_twist").output().no_feedthrough().unit("rad").describe("Flywheel twist against the crank throw (flexible torsion; 0 when rigid)");
    CRANK_BENDING_1 = real("crank_bending_1").output().no_feedthrough().unit("m").describe("Crankshaft bending mode 1 (in the throw plane, 420.5 Hz free-free): elastic crank-pin deflection along the throw (body y); 0 when rigid");
    CRANK_BENDING_2 = real("crank_bending_2").output().no_feedthrough().unit("m").describe("Crankshaft bending mode 2 (normal to the throw plane, 516.0 Hz free-free): elastic crank-pin deflection along body x; 0 when rigid");
    CONROD_DEFLECTION = real("conrod_deflection").output().no_feedthrough().unit("m").describe("Connecting-rod bending mode in the swing plane (1086.7 Hz free-free): elastic mid-span deflection relative to the chord of the end centres, along the rod's transverse axis (+X at TDC); 0 when rigid");
    WORK_GAS = real("work_gas").output().no_feedthrough().unit("J").describe("Work of the gas force on the piston since instantiation (integrated over the internal steps)");
    WORK_LOAD = real("work_load").output().no_feedthrough().unit("J").describe("Work of the load (dynamometer) torque since instantiation; negative when it absorbs");
    WORK_MB1 = real("work_mb1").output().no_feedthrough().unit("J").describe("Work of the front bearing's force and torque inputs on the crankshaft since instantiation (film forces and friction torque)");
    WORK_MB2 = real("work_mb2").output().no_feedthrough().unit("J").describe("Work of the flywheel-end bearing's force and torque inputs on the crankshaft since instantiation");
    WORK_SKIRT = real("work_skirt").output().no_feedthrough().unit("J").describe("Work of the skirt normal forces and skirt friction on the piston since instantiation");
    WORK_RING = real("work_ring").output().no_feedthrough().unit("J").describe("Work of the ring friction on the piston since instantiation");
    WORK_DAMPING = real("work_damping").output().no_feedthrough().unit("J").describe("Work of the internal dampers since instantiation (modal damping of the flexible modes, test-mode support and guide dampers); <= 0");
    WORK_DRIVE = real("work_drive").output().no_feedthrough().unit("J").describe("Work of the speed control's drive torque since instantiation (prescribed_speed), else 0");
    INTERNAL_STEPS = real("internal_steps").output().no_feedthrough().describe("Internal integrator steps in the last macro step");
    // outputs that need the accelerations (direct feedthrough)
    PISTON_A = real("piston_a").output().depends_on(&FORCE_INPUTS).unit("m/s2").describe("Piston axial acceleration");
    INERTIA_FORCE = real("inertia_force").output().depends_on(&FORCE_INPUTS).unit("N").describe("Reciprocating inertia force of the piston, -m_p * piston_a");
    PIN_FX = real("pin_fx").output().depends_on(&FORCE_INPUTS).unit("N").describe("Force of the rod on the piston at the pin, X");
    PIN_FY = real("pin_fy").output().depends_on(&FORCE_INPUTS).unit("N").describe("Force of the rod on the piston at the pin, Y");
    CRANKPIN_FX = real("crankpin_fx").output().depends_on(&FORCE_INPUTS).unit("N").describe("Force of the rod on the crank pin, X");
    CRANKPIN_FY = real("crankpin_fy").output().depends_on(&FORCE_INPUTS).unit("N").describe("Force of the rod on the crank pin, Y");
    PISTON_SIDE_FORCE = real("piston_side_force").output().depends_on(&FORCE_INPUTS).unit("N").describe("Total lateral liner force on the piston (skirt or ideal guide)");
    DRIVE_TORQUE = real("drive_torque").output().depends_on(&FORCE_INPUTS).unit("N.m").describe("Torque of the speed control (prescribed_speed), else 0");
    MB1_RX = real("mb1_rx").output().depends_on(&FORCE_INPUTS).unit("N").describe("Total support force on the front journal, X (inputs, springs, ideal reaction)");
    MB1_RY = real("mb1_ry").output().depends_on(&FORCE_INPUTS).unit("N").describe("Total support force on the front journal, Y");
    MB2_RX = real("mb2_rx").output().depends_on(&FORCE_INPUTS).unit("N").describe("Total support force on the flywheel-end journal, X");
    MB2_RY = real("mb2_ry").output().depends_on(&FORCE_INPUTS).unit("N").describe("Total support force on the flywheel-end journal, Y");
    // parameters
    CRANK_RADIUS = real("crank_radius").parameter().start(e6_data::engine::CRANK_RADIUS).unit("m").describe("Crank radius (E6: stroke 111.125 mm / 2)");
    CONROD_LENGTH = real("conrod_length").parameter().start(e6_data::engine::CONROD_LENGTH).unit("m").describe("Connecting rod length centre to centre (assumed 241.3 mm)");
    CRANK_OFFSET = real("crank_offset").parameter().start(e6_data::engine::CRANK_OFFSET).unit("m").describe("Crank axis offset towards the major thrust side");
    SPEED_INITIAL = real("speed_initial").parameter().start(e6_data::engine::SPEED).unit("rad/s").describe("Initial crank speed (1800 rpm)");
    THETA_INITIAL = real("theta_initial").parameter().start(0.0).unit("rad").describe("Initial crank angle");
    MB1_X_INITIAL = real("mb1_x_initial").parameter().start(0.0).unit("m").describe("Initial front journal centre X (floating bearings)");
    MB1_Y_INITIAL = real("mb1_y_initial").parameter().start(0.0).unit("m").describe("Initial front journal centre Y");
    MB2_X_INITIAL = real("mb2_x_initial").parameter().start(0.0).unit("m").describe("Initial flywheel-end journal centre X");
    MB2_Y_INITIAL = real("mb2_y_initial").parameter().start(0.0).unit("m").describe("Initial flywheel-end journal centre Y");
    LOAD_TORQUE = real("load_torque").parameter().start(0.0).unit("N.m").describe("Constant resisting load torque (used when load_table_file is empty; E6 mean 35 N m)");
    LOAD_TABLE_FILE = string("load_table_file").parameter().start_str("").describe("CSV of omega [rad/s], resisting torque [N m] (Akima); empty = constant");
    GRAVITY = boolean("gravity").parameter().start_bool(true).describe("Gravity along -Y on or off");
    GRAVITY_ACCELERATION = real("gravity_acceleration").parameter().start(e6_data::engine::GRAVITY).unit("m/s2").describe("Gravitational acceleration");
    PISTON_MASS = real("piston_mass").parameter().start(e6_data::inertia::PISTON_MASS).unit("kg").describe("Piston mass (Table 5.2)");
    PISTON_INERTIA = real("piston_inertia").parameter().start(e6_data::inertia::PISTON_INERTIA[2]).unit("kg.m2").describe("Piston inertia about the pin axis Z (Table 5.2 Izz)");
    PISTON_COM_ABOVE_PIN = real("piston_com_above_pin").parameter().start(e6_data::layout::PISTON_COM_ABOVE_PIN).unit("m").describe("Piston centre of mass above the pin (assumed)");
    SKIRT_TOP_ABOVE_PIN = real("skirt_top_above_pin").parameter().start(e6_data::layout::SKIRT_TOP_ABOVE_PIN).unit("m").describe("Top skirt edge above the pin (assumed)");
    SKIRT_BOTTOM_BELOW_PIN = real("skirt_bottom_below_pin").parameter().start(e6_data::layout::SKIRT_BOTTOM_BELOW_PIN).unit("m").describe("Bottom skirt edge below the pin (assumed)");
    PIN_BELOW_CROWN = real("pin_below_crown").parameter().start(e6_data::layout::PIN_BELOW_CROWN).unit("m").describe("Pin below the crown (assumed; reserved for crown-position outputs)");
    CONROD_MASS = real("conrod_mass").parameter().start(e6_data::inertia::CONROD_MASS).unit("kg").describe("Connecting rod mass (Table 5.2)");
    CONROD_INERTIA = real("conrod_inertia").parameter().start(e6_data::inertia::CONROD_IZZ_COM).unit("kg.m2").describe("Connecting rod inertia about Z through its centre of mass (Table 5.2 Iz is about the big end; transferred to the centre of mass); at most m a b");
    CONROD_COM_FROM_BIG_END = real("conrod_com_from_big_end").parameter().start(e6_data::inertia::CONROD_COM_FROM_BIG_END).unit("m").describe("Conrod centre of mass from the big end (105.5 mm: flexbody E6 rod model)");
    CRANKSHAFT_MASS = real("crankshaft_mass").parameter().start(e6_data::inertia::CRANKSHAFT_MASS).unit("kg").describe("Crankshaft mass (Table 5.2)");
    CRANKSHAFT_IXX = real("crankshaft_ixx").parameter().start(e6_data::inertia::CRANKSHAFT_INERTIA_COM[0]).unit("kg.m2").describe("Crankshaft principal inertia about its centre of mass, body x (Table 5.2 transferred from the axis)");
    CRANKSHAFT_IYY = real("crankshaft_iyy").parameter().start(e6_data::inertia::CRANKSHAFT_INERTIA_COM[1]).unit("kg.m2").describe("Crankshaft principal inertia about its centre of mass, body y (throw direction)");
    CRANKSHAFT_IZZ = real("crankshaft_izz").parameter().start(e6_data::inertia::CRANKSHAFT_INERTIA_COM[2]).unit("kg.m2").describe("Crankshaft principal inertia about its centre of mass, z (about the axis: plus m (x_c^2 + y_c^2), Table 5.2 Iz)");
    CRANKSHAFT_COM_X = real("crankshaft_com_x").parameter().start(e6_data::inertia::CRANKSHAFT_COM[0]).unit("m").describe("Crankshaft centre of mass, body x");
    CRANKSHAFT_COM_Y = real("crankshaft_com_y").parameter().start(e6_data::inertia::CRANKSHAFT_COM[1]).unit("m").describe("Crankshaft centre of mass, body y (along the throw; E6 -6.80 mm, towards the counterweights)");
    CRANKSHAFT_COM_Z = real("crankshaft_com_z").parameter().start(e6_data::inertia::CRANKSHAFT_COM[2]).unit("m").describe("Crankshaft centre of mass, z");
    FLYWHEEL_MASS = real("flywheel_mass").parameter().start(e6_data::inertia::FLYWHEEL_MASS).unit("kg").describe("Flywheel mass (Table 5.2)");
    FLYWHEEL_IXX = real("flywheel_ixx").parameter().start(e6_data::inertia::FLYWHEEL_INERTIA[0]).unit("kg.m2").describe("Flywheel inertia, body x");
    FLYWHEEL_IYY = real("flywheel_iyy").parameter().start(e6_data::inertia::FLYWHEEL_INERTIA[1]).unit("kg.m2").describe("Flywheel inertia, body y");
    FLYWHEEL_IZZ = real("flywheel_izz").parameter().start(e6_data::inertia::FLYWHEEL_INERTIA[2]).unit("kg.m2").describe("Flywheel inertia about the axis");
    FLYWHEEL_Z = real("flywheel_z").parameter().start(e6_data::layout::FLYWHEEL_Z).unit("m").describe("Flywheel centre along Z (assumed)");
    MB1_Z = real("mb1_z").parameter().start(e6_data::layout::MB1_Z).unit("m").describe("Front main bearing position along Z (assumed)");
    MB2_Z = real("mb2_z").parameter().start(e6_data::layout::MB2_Z).unit("m").describe("Flywheel-end main bearing position along Z (assumed)");
    IDEAL_BEARINGS = boolean("ideal_bearings").parameter().start_bool(false).describe("Main bearings as ideal revolute joints");
    IDEAL_PISTON_GUIDE = boolean("ideal_piston_guide").parameter().start_bool(false).describe("Piston on an ideal prismatic guide");
    PRESCRIBED_SPEED = boolean("prescribed_speed").parameter().start_bool(false).describe("Crank held at speed_initial (validation)");
    SUPPORT_STIFFNESS = real("support_stiffness").parameter().start(0.0).unit("N/m").describe("Test mode: isotropic spring at each journal, added to the bearing inputs");
    SUPPORT_DAMPING = real("support_damping").parameter().start(0.0).unit("N.s/m").describe("Test mode: damper at each journal");
    GUIDE_STIFFNESS = real("guide_stiffness").parameter().start(0.0).unit("N/m").describe("Test mode: lateral spring at each skirt edge, added to the skirt inputs");
    GUIDE_DAMPING = real("guide_damping").parameter().start(0.0).unit("N.s/m").describe("Test mode: lateral damper at each skirt edge");
    FLEXIBLE = boolean("flexible").parameter().start_bool(false).describe("Flexible crankshaft torsion: the flywheel twists against the crank throw (first torsional mode); false = rigid");
    TORSION_STIFFNESS = real("torsion_stiffness").parameter().start(physics::model::TORSION_STIFFNESS_DEFAULT).unit("N.m/rad").describe("Torsional stiffness throw - flywheel (default: the flexbody assembly's 735.9 Hz torsional mode with Table 5.2 inertias)");
    TORSION_DAMPING_RATIO = real("torsion_damping_ratio").parameter().start(e6_data::flexible::DAMPING_RATIO).describe("Modal damping ratio of the torsional mode");
    CRANK_BENDING = boolean("crank_bending").parameter().start_bool(true).describe("With flexible = true: also the crankshaft's first two free-free bending modes (needs floating bearings; locked with ideal_bearings)");
    BENDING_DAMPING_RATIO = real("bending_damping_ratio").parameter().start(e6_data::flexible::DAMPING_RATIO).describe("Modal damping ratio of the crankshaft bending modes");
    CONROD_BENDING = boolean("conrod_bending").parameter().start_bool(true).describe("With flexible = true: also the connecting rod's first free-free bending mode in the swing plane (1086.7 Hz; needs floating bearings, locked with ideal_bearings)");
    CONROD_DAMPING_RATIO = real("conrod_damping_ratio").parameter().start(e6_data::flexible::DAMPING_RATIO).describe("Modal damping ratio of the connecting-rod bending mode");
    RTOL = real("rtol").parameter().start(1e-6).describe("Relative tolerance of the internal integration");
    ATOL_POSITION = real("atol_position").parameter().start(1e-10).unit("m").describe("Absolute tolerance on coordinates (m or rad)");
    ATOL_VELOCITY = real("atol_velocity").parameter().start(1e-6).unit("m/s").describe("Absolute tolerance on velocities (m/s or rad/s)");
    MAX_INTERNAL_STEPS = integer("max_internal_steps").parameter().start_int(100000).describe("Most internal steps per macro step before the step is discarded");
    // the connecting-rod big-end bearing (docs/model.md section 4.7): declared last so
    // that the value references of the interface above stay as they were
    IDEAL_BIG_END = boolean("ideal_big_end").parameter().start_bool(true).describe("Big end as an ideal revolute joint (the thesis model); false: the crank pin floats in the big-end clearance under be_fx, be_fy, be_torque");
    BE_FX = real("be_fx").input().start(0.0).unit("N").describe("Big-end bearing force on the crank pin, rod frame x (transverse in the swing plane; +X at TDC); ignored with ideal_big_end");
    BE_FY = real("be_fy").input().start(0.0).unit("N").describe("Big-end bearing force on the crank pin, rod frame y (along the rod towards the small end); ignored with ideal_big_end");
    BE_TORQUE = real("be_torque").input().start(0.0).unit("N.m").describe("Big-end bearing torque on the crank pin about +Z (friction opposing be_omega > 0 is negative); the rod takes the reaction; ignored with ideal_big_end");
    BE_FX__D_BE_X = real("be_fx__d_be_x").input().start(0.0).unit("N/m").describe("Interface Jacobian d be_fx / d be_x at the step start (0 = none; see the convention above)");
    BE_FX__D_BE_Y = real("be_fx__d_be_y").input().start(0.0).unit("N/m").describe("Interface Jacobian d be_fx / d be_y at the step start (0 = none; see the convention above)");
    BE_FX__D_BE_VX = real("be_fx__d_be_vx").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d be_fx / d be_vx at the step start (0 = none; see the convention above)");
    BE_FX__D_BE_VY = real("be_fx__d_be_vy").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d be_fx / d be_vy at the step start (0 = none; see the convention above)");
    BE_FY__D_BE_X = real("be_fy__d_be_x").input().start(0.0).unit("N/m").describe("Interface Jacobian d be_fy / d be_x at the step start (0 = none; see the convention above)");
    BE_FY__D_BE_Y = real("be_fy__d_be_y").input().start(0.0).unit("N/m").describe("Interface Jacobian d be_fy / d be_y at the step start (0 = none; see the convention above)");
    BE_FY__D_BE_VX = real("be_fy__d_be_vx").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d be_fy / d be_vx at the step start (0 = none; see the convention above)");
    BE_FY__D_BE_VY = real("be_fy__d_be_vy").input().start(0.0).unit("N.s/m").describe("Interface Jacobian d be_fy / d be_vy at the step start (0 = none; see the convention above)");
    BE_X = real("be_x").output().no_feedthrough().unit("m").describe("Crank-pin centre relative to the big-end eye centre, rod frame x (0 with ideal_big_end)");
    BE_Y = real("be_y").output().no_feedthrough().unit("m").describe("Crank-pin centre relative to the big-end eye centre, rod frame y (along the rod towards the small end)");
    BE_VX = real("be_vx").output().no_feedthrough().unit("m/s").describe("Rate of be_x (velocity of the pin seen from the rotating big-end eye)");
    BE_VY = real("be_vy").output().no_feedthrough().unit("m/s").describe("Rate of be_y");
    BE_OMEGA = real("be_omega").output().no_feedthrough().unit("rad/s").describe("Angular speed of the crank pin relative to the connecting rod, omega - conrod_angle' (the big-end bearing's omega)");
    WORK_BE = real("work_be").output().no_feedthrough().unit("J").describe("Work of the big-end bearing's force and torque inputs on crank pin and rod since instantiation (0 with ideal_big_end)");
    CRANKPIN_FX_ROD = real("crankpin_fx_rod").output().depends_on(&FORCE_INPUTS).unit("N").describe("Force of the rod on the crank pin (crankpin_fx, crankpin_fy) in the rod frame, x");
    CRANKPIN_FY_ROD = real("crankpin_fy_rod").output().depends_on(&FORCE_INPUTS).unit("N").describe("Force of the rod on the crank pin in the rod frame, y (along the rod towards the small end; negative when the rod pushes the pin)");
}

/// The force inputs the direct-feedthrough outputs depend on (not the
/// linearisation inputs: fresh inputs are the forces at the current
/// kinematics, so the partials act only inside a step).
pub const FORCE_INPUTS: [&str; N_LOADS] = [
    "f_gas", "mb1_fx", "mb1_fy", "mb1_torque", "mb2_fx", "mb2_fy", "mb2_torque", "skirt_f_tt", "skirt_f_ta", "skirt_f_bt", "skirt_f_ba", "skirt_friction", "ring_friction",
    "be_fx", "be_fy", "be_torque",
];

/// The work outputs in the order of [`physics::model::WORK_NAMES`].
pub const WORK_OUTPUTS: [Vr; physics::model::N_WORK] = [WORK_GAS, WORK_LOAD, WORK_MB1, WORK_MB2, WORK_SKIRT, WORK_RING, WORK_DAMPING, WORK_DRIVE, WORK_BE];

/// The input value references in [`Loads`] order.
pub const INPUTS: [Vr; N_LOADS] =
    [F_GAS, MB1_FX, MB1_FY, MB1_TORQUE, MB2_FX, MB2_FY, MB2_TORQUE, SKIRT_F_TT, SKIRT_F_TA, SKIRT_F_BT, SKIRT_F_BA, SKIRT_FRICTION, RING_FRICTION, BE_FX, BE_FY, BE_TORQUE];

/// The interface-Jacobian inputs `<j>_f<a>__d_<j>_<b>`: journal `j`, force axis
/// `a` in `[fx, fy]`, kinematic `b` in `[x, y, vx, vy]` (layout of [`InterfacePartials::mb`]).
pub const MB_PARTIALS: [[[Vr; 4]; 2]; 2] = [[[MB1_FX__D_MB1_X, MB1_FX__D_MB1_Y, MB1_FX__D_MB1_VX, MB1_FX__D_MB1_VY], [MB1_FY__D_MB1_X, MB1_FY__D_MB1_Y, MB1_FY__D_MB1_VX, MB1_FY__D_MB1_VY]], [[MB2_FX__D_MB2_X, MB2_FX__D_MB2_Y, MB2_FX__D_MB2_VX, MB2_FX__D_MB2_VY], [MB2_FY__D_MB2_X, MB2_FY__D_MB2_Y, MB2_FY__D_MB2_VX, MB2_FY__D_MB2_VY]]];

/// The interface-Jacobian inputs `skirt_f_<f>__d_piston_<b>`: force `f` in
/// `[tt, ta, bt, ba]`, kinematic `b` in `[e_top, e_bot, de_top, de_bot]`
/// (layout of [`InterfacePartials::skirt`]).
pub const SKIRT_PARTIALS: [[Vr; 4]; 4] = [[SKIRT_F_TT__D_PISTON_E_TOP, SKIRT_F_TT__D_PISTON_E_BOT, SKIRT_F_TT__D_PISTON_DE_TOP, SKIRT_F_TT__D_PISTON_DE_BOT], [SKIRT_F_TA__D_PISTON_E_TOP, SKIRT_F_TA__D_PISTON_E_BOT, SKIRT_F_TA__D_PISTON_DE_TOP, SKIRT_F_TA__D_PISTON_DE_BOT], [SKIRT_F_BT__D_PISTON_E_TOP, SKIRT_F_BT__D_PISTON_E_BOT, SKIRT_F_BT__D_PISTON_DE_TOP, SKIRT_F_BT__D_PISTON_DE_BOT], [SKIRT_F_BA__D_PISTON_E_TOP, SKIRT_F_BA__D_PISTON_E_BOT, SKIRT_F_BA__D_PISTON_DE_TOP, SKIRT_F_BA__D_PISTON_DE_BOT]];

/// The interface-Jacobian inputs `be_f<a>__d_be_<b>`: force axis `a` in `[fx, fy]`
/// (rod frame), kinematic `b` in `[x, y, vx, vy]` (layout of [`InterfacePartials::be`]).
pub const BE_PARTIALS: [[Vr; 4]; 2] = [[BE_FX__D_BE_X, BE_FX__D_BE_Y, BE_FX__D_BE_VX, BE_FX__D_BE_VY], [BE_FY__D_BE_X, BE_FY__D_BE_Y, BE_FY__D_BE_VX, BE_FY__D_BE_VY]];

/// The interface partials as passed for the coming step.
pub fn partials_from_store(store: &Store) -> InterfacePartials {
    InterfacePartials {
        mb: MB_PARTIALS.map(|j| j.map(|a| a.map(|vr| store.real(vr)))),
        skirt: SKIRT_PARTIALS.map(|f| f.map(|vr| store.real(vr))),
        be: BE_PARTIALS.map(|a| a.map(|vr| store.real(vr))),
    }
}

/// The crank-train unit: its whole state (rollback copies exactly this).
#[derive(Debug, Serialize, Deserialize)]
pub struct CrankTrainUnit {
    pub sim: CrankTrain,
    /// The kinematics at the state `(q, v)` they were computed at (a cache: the outputs
    /// after a step, the outputs after the master sets new inputs, and the linearisation
    /// at the next step start all need them at the same state). Not part of the state.
    #[serde(skip)]
    kin: Option<Box<KinematicsAt>>,
    /// The evaluation at the state `(q, v)` and the inputs the outputs were last
    /// recomputed with after the master set them (a cache: the next step starts there
    /// when its inputs at the start are these, to the bit). Not part of the state.
    #[serde(skip)]
    start: Option<Box<StartAt>>,
}

/// [`physics::sim::StartEval`] with the state and inputs it belongs to.
#[derive(Clone, Debug)]
struct StartAt {
    q: physics::linalg::Vec7,
    v: physics::linalg::Vec7,
    loads: [f64; N_LOADS],
    start: physics::sim::StartEval,
}

/// [`physics::model::Kinematics`] with the state they belong to.
#[derive(Clone, Debug)]
struct KinematicsAt {
    q: physics::linalg::Vec7,
    v: physics::linalg::Vec7,
    kin: physics::model::Kinematics,
}

/// A copy is the state without the caches; copying into an instance (`clone_from`: the
/// FMU state saved every step, and restored) reuses its buffers (the load table) and
/// keeps its own caches, which hold the state they belong to.
impl Clone for CrankTrainUnit {
    fn clone(&self) -> Self {
        CrankTrainUnit { sim: self.sim.clone(), kin: None, start: None }
    }
    fn clone_from(&mut self, src: &Self) {
        let CrankTrain { params, q, v, integrator, tol, lin, work } = &src.sim;
        if self.sim.params != *params {
            // the caches hold kinematics and evaluations of the old parameters
            self.kin = None;
            self.start = None;
        }
        let d = &mut self.sim;
        if d.params != *params {
            d.params.clone_from(params);
        }
        d.q = *q;
        d.v = *v;
        d.integrator.clone_from(integrator);
        d.tol.clone_from(tol);
        d.lin = *lin;
        d.work = *work;
    }
}

impl CrankTrainUnit {
    /// The kinematics at the current state, from the cache when it holds this state
    /// (to the bit), else computed (and cached).
    fn kinematics(&mut self) -> Result<&physics::model::Kinematics, UnitError> {
        let (q, v) = (self.sim.q, self.sim.v);
        let bits = |x: &physics::linalg::Vec7| x.map(f64::to_bits);
        let hit = self.kin.as_ref().is_some_and(|c| bits(&c.q) == bits(&q) && bits(&c.v) == bits(&v));
        if !hit {
            let kin = physics::model::kinematics(&self.sim.params, &q, &v).map_err(UnitError::Other)?;
            match &mut self.kin {
                Some(c) => **c = KinematicsAt { q, v, kin },
                None => self.kin = Some(Box::new(KinematicsAt { q, v, kin })),
            }
        }
        Ok(&self.kin.as_ref().expect("cached above").kin)
    }
}

/// Parameters from the store (no validation; see [`Params::validate`]).
pub fn params_from_store(s: &Store, ctx: &Ctx) -> Result<Params, UnitError> {
    let load = load_from_store(s, ctx, LOAD_TABLE_FILE, LOAD_TORQUE)?;
    Ok(Params {
        crank_radius: s.real(CRANK_RADIUS),
        conrod_length: s.real(CONROD_LENGTH),
        crank_offset: s.real(CRANK_OFFSET),
        piston_mass: s.real(PISTON_MASS),
        piston_inertia: s.real(PISTON_INERTIA),
        piston_com_above_pin: s.real(PISTON_COM_ABOVE_PIN),
        skirt_top_above_pin: s.real(SKIRT_TOP_ABOVE_PIN),
        skirt_bottom_below_pin: s.real(SKIRT_BOTTOM_BELOW_PIN),
        pin_below_crown: s.real(PIN_BELOW_CROWN),
        conrod_mass: s.real(CONROD_MASS),
        conrod_inertia: s.real(CONROD_INERTIA),
        conrod_com_from_big_end: s.real(CONROD_COM_FROM_BIG_END),
        crankshaft_mass: s.real(CRANKSHAFT_MASS),
        crankshaft_inertia: [s.real(CRANKSHAFT_IXX), s.real(CRANKSHAFT_IYY), s.real(CRANKSHAFT_IZZ)],
        crankshaft_com: [s.real(CRANKSHAFT_COM_X), s.real(CRANKSHAFT_COM_Y), s.real(CRANKSHAFT_COM_Z)],
        flywheel_mass: s.real(FLYWHEEL_MASS),
        flywheel_inertia: [s.real(FLYWHEEL_IXX), s.real(FLYWHEEL_IYY), s.real(FLYWHEEL_IZZ)],
        flywheel_z: s.real(FLYWHEEL_Z),
        mb1_z: s.real(MB1_Z),
        mb2_z: s.real(MB2_Z),
        gravity: if s.boolean(GRAVITY) { s.real(GRAVITY_ACCELERATION) } else { 0.0 },
        ideal_bearings: s.boolean(IDEAL_BEARINGS),
        ideal_piston_guide: s.boolean(IDEAL_PISTON_GUIDE),
        prescribed_speed: s.boolean(PRESCRIBED_SPEED),
        theta_initial: s.real(THETA_INITIAL),
        speed_initial: s.real(SPEED_INITIAL),
        journal_initial: [[s.real(MB1_X_INITIAL), s.real(MB1_Y_INITIAL)], [s.real(MB2_X_INITIAL), s.real(MB2_Y_INITIAL)]],
        support_stiffness: s.real(SUPPORT_STIFFNESS),
        support_damping: s.real(SUPPORT_DAMPING),
        guide_stiffness: s.real(GUIDE_STIFFNESS),
        guide_damping: s.real(GUIDE_DAMPING),
        load,
        flexible: s.boolean(FLEXIBLE),
        torsion_stiffness: s.real(TORSION_STIFFNESS),
        torsion_damping_ratio: s.real(TORSION_DAMPING_RATIO),
        crank_bending: s.boolean(CRANK_BENDING),
        bending_damping_ratio: s.real(BENDING_DAMPING_RATIO),
        conrod_bending: s.boolean(CONROD_BENDING),
        conrod_damping_ratio: s.real(CONROD_DAMPING_RATIO),
        ideal_big_end: s.boolean(IDEAL_BIG_END),
    })
}

/// The load torque: the table file named by `file` (resolved against the FMU's
/// resources or the working folder) or, when it is empty, the constant `constant`.
pub fn load_from_store(s: &Store, ctx: &Ctx, file: Vr, constant: Vr) -> Result<LoadTorque, UnitError> {
    let file = s.string(file).trim().to_string();
    if file.is_empty() {
        return Ok(LoadTorque::Constant(s.real(constant)));
    }
    let path = ctx.resolve_path(&file);
    // Where it was looked for: the absolute path.
    let shown = std::path::absolute(&path).unwrap_or(path.clone()).display().to_string();
    let text = std::fs::read_to_string(&path).map_err(|e| UnitError::File { file: shown.clone(), line: 0, reason: format!("cannot read the load table: {e}") })?;
    Ok(LoadTorque::Table(parse_table(&text).map_err(|(line, reason)| UnitError::File { file: shown, line, reason })?))
}

fn tolerances(s: &Store) -> Result<Tolerances, UnitError> {
    tolerances_from(s, [RTOL, ATOL_POSITION, ATOL_VELOCITY, MAX_INTERNAL_STEPS])
}

/// The internal integrator's tolerances from the parameters `[rtol, atol_position,
/// atol_velocity, max_internal_steps]`, each checked.
pub fn tolerances_from(s: &Store, [rtol, atol_position, atol_velocity, max_internal_steps]: [Vr; 4]) -> Result<Tolerances, UnitError> {
    let pos = |vr, name: &str| {
        let x = s.real(vr);
        if x > 0.0 && x.is_finite() {
            Ok(x)
        } else {
            Err(UnitError::parameter(name, x, "must be positive"))
        }
    };
    let max_steps = s.integer(max_internal_steps);
    if max_steps < 1 {
        return Err(UnitError::parameter("max_internal_steps", max_steps, "must be at least 1"));
    }
    Ok(Tolerances { rtol: pos(rtol, "rtol")?, atol_q: pos(atol_position, "atol_position")?, atol_v: pos(atol_velocity, "atol_velocity")?, max_steps: max_steps as u32 })
}

/// The current input values as [`Loads`].
pub fn loads_now(store: &Store) -> Loads {
    Loads::from_array(&INPUTS.map(|vr| store.real(vr)))
}

/// The inputs over the coming step: values and the derivatives the master passed.
pub fn load_path(store: &Store) -> LoadPath {
    LoadPath { value: INPUTS.map(|vr| store.real(vr)), derivatives: INPUTS.map(|vr| [1, 2, 3].map(|k| store.input_derivative(vr, k))) }
}

fn write_outputs(o: &Outputs, stats_steps: u32, p: &physics::model::Params, store: &mut Store) {
    let r = &o.reactions;
    let piston_mass = p.piston_mass;
    let a_kin = physics::kinematics::piston_acceleration(p.crank_radius, p.conrod_length, p.crank_offset, o.theta, o.omega);
    // global -> rod frame: x = (cos phi, sin phi), y = (-sin phi, cos phi)
    let (sp, cph) = o.conrod_angle.sin_cos();
    let cp_rod = [r.crank_pin[0] * cph + r.crank_pin[1] * sp, r.crank_pin[1] * cph - r.crank_pin[0] * sp];
    for (vr, x) in [
        (PISTON_A_KINEMATIC, a_kin),
        (THETA, o.theta),
        (OMEGA, o.omega),
        (PISTON_Y, o.piston_y),
        (PISTON_S, o.piston_s),
        (PISTON_V, o.piston_v),
        (PISTON_E_TOP, o.piston_e_top),
        (PISTON_E_BOT, o.piston_e_bot),
        (PISTON_DE_TOP, o.piston_de_top),
        (PISTON_DE_BOT, o.piston_de_bot),
        (PISTON_TILT, o.piston_tilt),
        (MB1_X, o.mb[0][0]),
        (MB1_Y, o.mb[0][1]),
        (MB1_VX, o.mb_v[0][0]),
        (MB1_VY, o.mb_v[0][1]),
        (MB2_X, o.mb[1][0]),
        (MB2_Y, o.mb[1][1]),
        (MB2_VX, o.mb_v[1][0]),
        (MB2_VY, o.mb_v[1][1]),
        (PISTON_X, o.piston_x),
        (CONROD_ANGLE, o.conrod_angle),
        (FLYWHEEL_X, o.flywheel[0]),
        (FLYWHEEL_Y, o.flywheel[1]),
        (FLYWHEEL_OMEGA, o.flywheel_omega),
        (FLYWHEEL_TWIST, o.flywheel_twist),
        (CRANK_BENDING_1, o.crank_bending[0]),
        (CRANK_BENDING_2, o.crank_bending[1]),
        (CONROD_DEFLECTION, o.conrod_bending),
        (CRANK_TILT_X, o.crank_tilt[0]),
        (CRANK_TILT_Y, o.crank_tilt[1]),
        (KINETIC_ENERGY, o.kinetic_energy),
        (POTENTIAL_ENERGY, o.potential_energy),
        (LOAD_TORQUE_APPLIED, o.load_torque),
        (WORK_GAS, o.work[physics::model::W_GAS]),
        (WORK_LOAD, o.work[physics::model::W_LOAD]),
        (WORK_MB1, o.work[physics::model::W_MB1]),
        (WORK_MB2, o.work[physics::model::W_MB2]),
        (WORK_SKIRT, o.work[physics::model::W_SKIRT]),
        (WORK_RING, o.work[physics::model::W_RING]),
        (WORK_DAMPING, o.work[physics::model::W_DAMPING]),
        (WORK_DRIVE, o.work[physics::model::W_DRIVE]),
        (WORK_BE, o.work[physics::model::W_BE]),
        (BE_X, o.be[0]),
        (BE_Y, o.be[1]),
        (BE_VX, o.be_v[0]),
        (BE_VY, o.be_v[1]),
        (BE_OMEGA, o.be_omega),
        (CRANKPIN_FX_ROD, cp_rod[0]),
        (CRANKPIN_FY_ROD, cp_rod[1]),
        (INTERNAL_STEPS, stats_steps as f64),
        (PISTON_A, o.piston_a),
        (INERTIA_FORCE, -piston_mass * o.piston_a),
        (PIN_FX, r.pin[0]),
        (PIN_FY, r.pin[1]),
        (CRANKPIN_FX, r.crank_pin[0]),
        (CRANKPIN_FY, r.crank_pin[1]),
        (PISTON_SIDE_FORCE, r.side_force),
        (DRIVE_TORQUE, r.drive_torque),
        (MB1_RX, r.journal[0][0]),
        (MB1_RY, r.journal[0][1]),
        (MB2_RX, r.journal[1][0]),
        (MB2_RY, r.journal[1][1]),
    ] {
        store.set_real(vr, x);
    }
}

impl CrankTrainUnit {
    fn refresh(&mut self, store: &mut Store) -> Result<(), UnitError> {
        // fresh inputs are the forces at the current kinematics: no linearised correction
        let inputs = INPUTS.map(|vr| store.real(vr));
        self.kinematics()?;
        let kin = &self.kin.as_ref().expect("cached above").kin;
        let (o, start) = self.sim.outputs_and_start(kin, &Loads::from_array(&inputs), &Linearisation::default()).map_err(UnitError::Other)?;
        let at = StartAt { q: self.sim.q, v: self.sim.v, loads: inputs, start };
        match &mut self.start {
            Some(c) => **c = at,
            None => self.start = Some(Box::new(at)),
        }
        write_outputs(&o, self.sim.integrator.stats.steps, &self.sim.params, store);
        Ok(())
    }
}

impl Unit for CrankTrainUnit {
    fn spec() -> ModelSpec {
        let mut spec = ModelSpec::new(
            "crank_train",
            env!("CARGO_CRATE_NAME"),
            "Ricardo E6 crank train: piston with secondary motion, connecting rod, crankshaft-flywheel floating in two main bearings",
            variables(),
        );
        spec.capabilities.can_interpolate_inputs = true;
        spec.capabilities.max_output_derivative_order = 0;
        spec
    }

    fn new(store: &Store, ctx: &mut Ctx) -> Result<Self, UnitError> {
        let params = params_from_store(store, ctx)?;
        params.validate().map_err(|e| UnitError::parameter(&e.parameter, e.value, &e.reason))?;
        let tol = tolerances(store)?;
        let sim = CrankTrain::new(params, tol).map_err(UnitError::Other)?;
        Ok(CrankTrainUnit { sim, kin: None, start: None })
    }

    fn compute_outputs(&mut self, _time: f64, store: &mut Store, _ctx: &mut Ctx) -> Result<(), UnitError> {
        self.refresh(store)
    }

    fn do_step(&mut self, time: f64, h: f64, store: &mut Store, _ctx: &mut Ctx) -> Result<StepOutcome, UnitError> {
        let path = load_path(store);
        // linearisation about the step-start kinematics (None where all partials are 0)
        let partials = partials_from_store(store);
        self.kinematics()?;
        let kin = &self.kin.as_ref().expect("cached above").kin;
        self.sim.set_linearisation_from(kin, &partials);
        // a failed step leaves q, v and the step-size history unchanged (only the
        // diagnostic counters moved): the master may retry a smaller step
        // the evaluation the outputs were recomputed with after the master set these
        // inputs is the step's first (same state, same inputs, and the linearisation's
        // forces exactly 0 at the state it is taken about when its partials are finite)
        let same = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        let finite = partials.mb.iter().flatten().flatten().chain(partials.skirt.iter().flatten()).chain(partials.be.iter().flatten()).all(|x| x.is_finite());
        let start = self.start.as_ref().filter(|c| {
            finite && same(&c.q, &self.sim.q) && same(&c.v, &self.sim.v) && same(&c.loads, &path.array_at(0.0))
        });
        let start = start.map(|c| c.start.clone());
        if let Err(e) = self.sim.step_from(h, &path, start.as_ref()) {
            return Ok(StepOutcome::Discard(format!("crank_train: step {h:e} s at t = {time:e} s: {e}")));
        }
        // a floating big end without a bearing that holds it: a bad set-up, not a step to retry
        if let Some(why) = self.sim.big_end_escaped() {
            return Err(UnitError::Other(format!("crank_train: at t = {:e} s: {why}", time + h)));
        }
        // outputs at the step end, with the inputs at the step end (Taylor polynomial)
        self.kinematics()?;
        let kin = &self.kin.as_ref().expect("cached above").kin;
        let o = self.sim.outputs_from(kin, &path.at(h), &self.sim.lin).map_err(UnitError::Other)?;
        write_outputs(&o, self.sim.integrator.stats.steps, &self.sim.params, store);
        Ok(StepOutcome::Completed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_export::testing::{check_spec, Harness};
    use physics::sim::CrankTrain;

    #[test]
    fn declaration_is_valid_and_has_the_section_8_interface() {
        check_spec(&CrankTrainUnit::spec()).unwrap();
        let spec = CrankTrainUnit::spec();
        for name in [
            "f_gas", "mb1_fx", "mb1_fy", "mb1_torque", "mb2_fx", "mb2_fy", "mb2_torque", "skirt_f_tt", "skirt_f_ta", "skirt_f_bt", "skirt_f_ba",
            "skirt_friction", "ring_friction",
        ] {
            assert_eq!(spec.find(name).unwrap().causality, fmu_export::Causality::Input, "{name}");
        }
        for name in [
            "theta", "omega", "piston_y", "piston_s", "piston_v", "piston_e_top", "piston_e_bot", "piston_de_top", "piston_de_bot", "piston_tilt",
            "mb1_x", "mb1_y", "mb1_vx", "mb1_vy", "mb2_x", "mb2_y", "mb2_vx", "mb2_vy",
        ] {
            let v = spec.find(name).unwrap();
            assert_eq!(v.causality, fmu_export::Causality::Output, "{name}");
            assert_eq!(v.depends_on, Some(vec![]), "{name} must come from the state");
        }
        assert!(spec.capabilities.can_interpolate_inputs);
    }

    #[test]
    fn load_path_is_the_store_input_polynomial() {
        // the physics follows exactly Store::input_at (the FMI input-derivative polynomial)
        let mut h = Harness::<CrankTrainUnit>::new(|_| {}).unwrap();
        for (i, &vr) in INPUTS.iter().enumerate() {
            h.store.set_real(vr, 10.0 + i as f64);
            for k in 1..=3 {
                h.store.set_input_derivative(vr, k, (i * k) as f64 * 1.5 - 3.0);
            }
        }
        let path = load_path(&h.store);
        let dt = 3.7e-5;
        let l = path.at(dt);
        let got = [l.f_gas, l.mb1_fx, l.mb1_fy, l.mb1_torque, l.mb2_fx, l.mb2_fy, l.mb2_torque, l.skirt_f_tt, l.skirt_f_ta, l.skirt_f_bt, l.skirt_f_ba, l.skirt_friction, l.ring_friction, l.be_fx, l.be_fy, l.be_torque];
        for (i, &vr) in INPUTS.iter().enumerate() {
            assert_eq!(got[i], h.store.input_at(vr, dt));
        }
    }

    #[test]
    fn rollback_through_postcard_continues_bit_identically() {
        let mut h = Harness::<CrankTrainUnit>::new(|s| {
            s.set_real(SUPPORT_STIFFNESS, 1e8);
            s.set_real(GUIDE_STIFFNESS, 1e6);
        })
        .unwrap();
        h.store.set_real(F_GAS, 8e3);
        h.store.set_real(SKIRT_F_TT, 30.0);
        let dt = 0.1f64.to_radians() / 188.5;
        for _ in 0..50 {
            h.step(dt).unwrap();
        }
        // save (as fmi2SerializeFMUstate does: unit + store), run on, restore, rerun
        let saved = postcard::to_allocvec(&(&h.unit, &h.store)).unwrap();
        let t_saved = h.time;
        let mut first = Vec::new();
        for i in 0..50 {
            h.store.set_input_derivative(MB1_FY, 1, 100.0 * i as f64);
            h.step(dt).unwrap();
            first.push(h.store.real(MB2_Y).to_bits());
            first.extend(WORK_OUTPUTS.map(|vr| h.store.real(vr).to_bits()));
        }
        let (unit, store): (CrankTrainUnit, Store) = postcard::from_bytes(&saved).unwrap();
        h.unit = unit;
        h.store = store;
        h.time = t_saved;
        // the work accumulators are part of the unit state: restored with it, they go on
        // from the saved values (not from 0), bit for bit
        assert_ne!(h.unit.sim.work, [0.0; physics::model::N_WORK]);
        for (i, bits) in first.chunks(1 + WORK_OUTPUTS.len()).enumerate() {
            h.store.set_input_derivative(MB1_FY, 1, 100.0 * i as f64);
            h.step(dt).unwrap();
            assert_eq!(h.store.real(MB2_Y).to_bits(), bits[0], "step {i}");
            for (k, vr) in WORK_OUTPUTS.iter().enumerate() {
                assert_eq!(h.store.real(*vr).to_bits(), bits[1 + k], "step {i} {}", physics::model::WORK_NAMES[k]);
            }
        }
    }

    #[test]
    fn clone_from_a_saved_state_continues_as_a_fresh_copy() {
        // independent value: a run restored from a fresh `clone` (the derived copy of the
        // whole state); restoring by `clone_from` into the live instance, which keeps its
        // own caches and load-table buffers, must continue bit for bit the same
        let mut h = Harness::<CrankTrainUnit>::new(|s| {
            s.set_real(SUPPORT_STIFFNESS, 1e8);
            s.set_real(GUIDE_STIFFNESS, 1e6);
        })
        .unwrap();
        h.store.set_real(F_GAS, 8e3);
        let dt = 0.1f64.to_radians() / 188.5;
        for _ in 0..20 {
            h.step(dt).unwrap();
        }
        let (saved, store, t) = (h.unit.clone(), h.store.clone(), h.time);
        assert!(saved.kin.is_none() && saved.start.is_none());
        let run = |h: &mut Harness<CrankTrainUnit>| {
            let mut out = Vec::new();
            for i in 0..20 {
                h.store.set_real(F_GAS, 8e3 + 10.0 * i as f64);
                h.refresh().unwrap();
                h.step(dt).unwrap();
                out.push([MB1_X, MB2_Y, PISTON_A, WORK_GAS].map(|vr| h.store.real(vr).to_bits()));
            }
            out
        };
        let first = run(&mut h);
        assert!(h.unit.kin.is_some() && h.unit.start.is_some());
        // restore by clone_from (the live instance's caches stay: they are keyed by the state)
        h.unit.clone_from(&saved);
        h.store = store.clone();
        h.time = t;
        assert_eq!(h.unit.sim, saved.sim);
        assert_eq!(run(&mut h), first);
        // and from a plain copy
        h.unit = saved.clone();
        h.store = store;
        h.time = t;
        assert_eq!(run(&mut h), first);
        // clone_from also copies different parameters
        let mut other = saved.clone();
        other.sim.params.crank_radius *= 1.01;
        h.unit.clone_from(&other);
        assert_eq!(h.unit.sim, other.sim);
    }

    #[test]
    fn ideal_prescribed_run_reports_kinematics_and_reactions() {
        // theta = omega t exactly; piston at TDC at t = 0 (s = 0, y = L + r)
        let mut h = Harness::<CrankTrainUnit>::new(|s| {
            s.set_boolean(IDEAL_BEARINGS, true);
            s.set_boolean(IDEAL_PISTON_GUIDE, true);
            s.set_boolean(PRESCRIBED_SPEED, true);
        })
        .unwrap();
        assert!((h.store.real(PISTON_Y) - (0.2413 + 0.0555625)).abs() < 1e-15);
        assert!(h.store.real(PISTON_S).abs() < 1e-15);
        let w = h.store.real(SPEED_INITIAL);
        h.store.set_real(F_GAS, 1e4);
        h.step(1e-3).unwrap();
        assert!((h.store.real(THETA) - w * 1e-3).abs() < 1e-12);
        // the gas force pushes the piston, rod and crank down: the supports push the journals up.
        // Statics of the gas load path: the same prescribed motion without the gas force
        // has the same inertia and weight reactions, and the ideal guide reacts along X
        // only, so the Y reactions differ by exactly the gas force (to round-off, 1e-9
        // of it: reactions of order 1e4 N from sums of terms of the same order)
        let mut h0 = Harness::<CrankTrainUnit>::new(|s| {
            s.set_boolean(IDEAL_BEARINGS, true);
            s.set_boolean(IDEAL_PISTON_GUIDE, true);
            s.set_boolean(PRESCRIBED_SPEED, true);
        })
        .unwrap();
        h0.step(1e-3).unwrap();
        assert_eq!(h0.store.real(THETA), h.store.real(THETA));
        let sum_y = |h: &Harness<CrankTrainUnit>| h.store.real(MB1_RY) + h.store.real(MB2_RY);
        let gas_share = sum_y(&h) - sum_y(&h0);
        assert!((gas_share - 1e4).abs() < 1e-9 * 1e4, "Y reactions carry {gas_share} N of the 1e4 N gas force");
    }

    #[test]
    fn initial_journal_positions_are_reported_back() {
        // the inverse pose map must reproduce the requested journal centres exactly (to rounding)
        let h = Harness::<CrankTrainUnit>::new(|s| {
            s.set_real(MB1_X_INITIAL, 3e-6);
            s.set_real(MB1_Y_INITIAL, -12e-6);
            s.set_real(MB2_X_INITIAL, -5e-6);
            s.set_real(MB2_Y_INITIAL, -18e-6);
        })
        .unwrap();
        for (vr, x) in [(MB1_X, 3e-6), (MB1_Y, -12e-6), (MB2_X, -5e-6), (MB2_Y, -18e-6)] {
            assert!((h.store.real(vr) - x).abs() < 1e-18, "{} vs {x}", h.store.real(vr));
        }
    }

    #[test]
    fn non_physical_parameters_and_bad_tables_are_refused() {
        let e = Harness::<CrankTrainUnit>::new(|s| s.set_real(CONROD_LENGTH, 0.05)).err().unwrap();
        assert!(e.to_string().contains("conrod_length"), "{e}");
        let e = Harness::<CrankTrainUnit>::new(|s| s.set_real(PISTON_MASS, 0.0)).err().unwrap();
        assert!(e.to_string().contains("piston_mass"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("load.csv");
        std::fs::write(&f, "omega,torque\n100,30\n200,oops\n").unwrap();
        let e = Harness::<CrankTrainUnit>::new(|s| s.set_string(LOAD_TABLE_FILE, f.to_str().unwrap())).err().unwrap();
        assert!(e.to_string().contains("load.csv:3:"), "{e}");
    }

    #[test]
    fn work_outputs_are_declared_from_the_state_and_accumulate() {
        let spec = CrankTrainUnit::spec();
        for (name, vr) in physics::model::WORK_NAMES.iter().zip(WORK_OUTPUTS) {
            let v = spec.find(name).unwrap_or_else(|| panic!("{name} missing"));
            assert_eq!(v.vr, vr, "{name}");
            assert_eq!(v.causality, fmu_export::Causality::Output, "{name}");
            assert_eq!(v.depends_on, Some(vec![]), "{name} must come from the state");
        }
        // start at 0; at prescribed constant speed a 35 N m load does -T w t over 1 ms
        // (-35 x 0.18850 = -6.597 J, closed form)
        let mut h = Harness::<CrankTrainUnit>::new(|s| {
            s.set_boolean(IDEAL_BEARINGS, true);
            s.set_boolean(IDEAL_PISTON_GUIDE, true);
            s.set_boolean(PRESCRIBED_SPEED, true);
            s.set_real(LOAD_TORQUE, 35.0);
        })
        .unwrap();
        assert_eq!(WORK_OUTPUTS.map(|vr| h.store.real(vr)), [0.0; physics::model::N_WORK]);
        h.step(1e-3).unwrap();
        let w = h.store.real(SPEED_INITIAL) * 1e-3;
        assert!((h.store.real(WORK_LOAD) + 35.0 * w).abs() < 1e-12, "{}", h.store.real(WORK_LOAD));
    }

    #[test]
    fn fmi_start_values_are_the_e6_defaults() {
        // one source: the declared start values and Params::e6() both come from e6_data
        let store = Store::from_spec(&CrankTrainUnit::spec());
        assert_eq!(params_from_store(&store, &Ctx::new("t")).unwrap(), Params::e6());
    }

    /// The refusal of `set` at instantiation: (parameter name, reason).
    fn refusal(set: impl FnOnce(&mut Store)) -> (String, String) {
        match Harness::<CrankTrainUnit>::new(set).err().expect("must be refused") {
            UnitError::Parameter { name, reason, .. } => (name, reason),
            e => panic!("not a parameter refusal: {e}"),
        }
    }

    #[test]
    fn impossible_inertias_are_refused_at_instantiation_naming_the_parameter_and_the_bound() {
        // the audit's values: Table 5.2's 0.045745 kg m^2 about a centre of mass at L/3
        // exceed m a b = 2.01 x 0.080433 x 0.160867 = 0.026008 kg m^2 (hand calculation)
        let (name, reason) = refusal(|s| {
            s.set_real(CONROD_INERTIA, 0.045745);
            s.set_real(CONROD_COM_FROM_BIG_END, 0.2413 / 3.0);
        });
        assert_eq!(name, "conrod_inertia");
        assert!(reason.contains("m a b = 2.600") && reason.contains("big end"), "{reason}");
        // the same big-end value about the default centre of mass (105.5 mm): m a b = 0.0288
        let (name, reason) = refusal(|s| s.set_real(CONROD_INERTIA, 0.045745));
        assert_eq!(name, "conrod_inertia");
        assert!(reason.contains("2.879"), "{reason}");
        // the centre of mass beyond the small end
        assert_eq!(refusal(|s| s.set_real(CONROD_COM_FROM_BIG_END, 0.25)).0, "conrod_com_from_big_end");
        // triangle inequalities: crankshaft Izz > Ixx + Iyy, flywheel Ixx > Iyy + Izz
        let (name, reason) = refusal(|s| s.set_real(CRANKSHAFT_IZZ, 0.5));
        assert_eq!(name, "crankshaft_izz");
        assert!(reason.contains("triangle inequality"), "{reason}");
        assert_eq!(refusal(|s| s.set_real(FLYWHEEL_IXX, 4.0)).0, "flywheel_ixx");
        // the E6 defaults (and the bound's equality case, a two-point-mass rod) pass
        Harness::<CrankTrainUnit>::new(|_| {}).unwrap();
        Harness::<CrankTrainUnit>::new(|s| s.set_real(CONROD_INERTIA, 2.01 * 0.1055 * (0.2413 - 0.1055))).unwrap();
        // through the unit's error text (what the master logs)
        let e = Harness::<CrankTrainUnit>::new(|s| s.set_real(CONROD_INERTIA, 0.045745)).err().unwrap();
        assert!(e.to_string().contains("conrod_inertia"), "{e}");
    }

    #[test]
    fn load_table_decelerates_the_free_crank() {
        // ideal joints, no gas: the flywheel decelerates under the table torque ~ T(omega);
        // over 10 ms the speed drop is about T dt / I_total (I ~ 2.48 kg m2 plus the rod share)
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("load.csv");
        std::fs::write(&f, "omega,torque\n0,50\n150,50\n200,50\n").unwrap();
        let mut h = Harness::<CrankTrainUnit>::new(|s| {
            s.set_string(LOAD_TABLE_FILE, f.to_str().unwrap());
            s.set_boolean(IDEAL_BEARINGS, true);
            s.set_boolean(IDEAL_PISTON_GUIDE, true);
            s.set_real(CONROD_MASS, 0.0);
            s.set_real(CONROD_INERTIA, 0.0);
            s.set_real(PISTON_MASS, 0.0);
            s.set_real(PISTON_INERTIA, 0.0);
            // the crankshaft's offset centre of mass would exchange potential energy with gravity
            s.set_boolean(GRAVITY, false);
        })
        .unwrap();
        let w0 = h.store.real(OMEGA);
        for _ in 0..10 {
            h.step(1e-3).unwrap();
        }
        assert_eq!(h.store.real(LOAD_TORQUE_APPLIED), 50.0);
        // Table 5.2: crankshaft Iz (about the axis) + flywheel Iz
        let i_axis = 0.030071 + 2.454628;
        let expected = w0 - 50.0 * 1e-2 / i_axis;
        assert!((h.store.real(OMEGA) - expected).abs() < 1e-6, "{} vs {}", h.store.real(OMEGA), expected);
    }

    // ---- interface-Jacobian linearisation ----

    /// Film-like support of the E6 main bearing linearised at eccentricity 0.6.
    const K_FILM: f64 = 2e9;
    const C_FILM: f64 = 1.2e7;

    /// Floating crank on the ideal piston guide, journals displaced from the bushing centres.
    fn floating(s: &mut Store) {
        s.set_boolean(IDEAL_PISTON_GUIDE, true);
        s.set_real(MB1_X_INITIAL, 4e-6);
        s.set_real(MB1_Y_INITIAL, -3e-6);
        s.set_real(MB2_X_INITIAL, -2e-6);
        s.set_real(MB2_Y_INITIAL, 5e-6);
    }

    const JOURNAL_OUT: [[Vr; 4]; 2] = [[MB1_X, MB1_Y, MB1_VX, MB1_VY], [MB2_X, MB2_Y, MB2_VX, MB2_VY]];

    /// How the support force reaches the crank train.
    #[derive(Clone, Copy, PartialEq)]
    enum Support {
        /// The unit's own spring-damper (reference).
        Internal,
        /// Force input `F = -k x - c v` from the previous step's outputs, held (explicit co-simulation).
        Explicit,
        /// As `Explicit`, plus the exact interface Jacobian `dF/dx = -k`, `dF/dv = -c`.
        Jacobian,
    }

    /// Journal centres after each macro step; `None` once the run failed or left the clearance scale.
    fn support_run(mode: Support, h: f64, steps: usize) -> Vec<Option<[f64; 4]>> {
        let mut u = Harness::<CrankTrainUnit>::new(|s| {
            floating(s);
            if mode == Support::Internal {
                s.set_real(SUPPORT_STIFFNESS, K_FILM);
                s.set_real(SUPPORT_DAMPING, C_FILM);
            }
        })
        .unwrap();
        let mut out = Vec::new();
        for _ in 0..steps {
            if mode != Support::Internal {
                for j in 0..2 {
                    let o = JOURNAL_OUT[j].map(|vr| u.store.real(vr));
                    for a in 0..2 {
                        u.store.set_real(INPUTS[[1, 2, 4, 5][2 * j + a]], -K_FILM * o[a] - C_FILM * o[2 + a]);
                        if mode == Support::Jacobian {
                            u.store.set_real(MB_PARTIALS[j][a][a], -K_FILM);
                            u.store.set_real(MB_PARTIALS[j][a][2 + a], -C_FILM);
                        }
                    }
                }
            }
            let ok = matches!(u.step(h), Ok(StepOutcome::Completed));
            let x = [MB1_X, MB1_Y, MB2_X, MB2_Y].map(|vr| u.store.real(vr));
            if !ok || x.iter().any(|v| !(v.abs() < 1e-3)) {
                out.push(None);
                break;
            }
            out.push(Some(x));
        }
        out
    }

    fn amplitude(x: &[f64; 4]) -> f64 {
        x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    #[test]
    fn linearisation_inputs_are_declared_and_never_output_dependencies() {
        let spec = CrankTrainUnit::spec();
        let mut names = Vec::new();
        for j in ["mb1", "mb2"] {
            for f in ["fx", "fy"] {
                for k in ["x", "y", "vx", "vy"] {
                    names.push(format!("{j}_{f}__d_{j}_{k}"));
                }
            }
        }
        for f in ["tt", "ta", "bt", "ba"] {
            for k in ["e_top", "e_bot", "de_top", "de_bot"] {
                names.push(format!("skirt_f_{f}__d_piston_{k}"));
            }
        }
        assert_eq!(names.len(), 32);
        let vrs: Vec<Vr> = MB_PARTIALS.iter().flatten().flatten().chain(SKIRT_PARTIALS.iter().flatten()).copied().collect();
        for (name, vr) in names.iter().zip(vrs) {
            let v = spec.find(name).unwrap_or_else(|| panic!("{name} missing"));
            assert_eq!(v.causality, fmu_export::Causality::Input, "{name}");
            assert_eq!(v.vr, vr, "{name}: layout of MB_PARTIALS / SKIRT_PARTIALS");
            assert_eq!(Store::from_spec(&spec).real(vr), 0.0, "{name} start");
            for out in spec.variables.iter().filter(|o| o.causality == fmu_export::Causality::Output) {
                let deps = out.depends_on.as_ref().unwrap_or_else(|| panic!("{} must list its dependencies", out.name));
                assert!(!deps.contains(name), "{} depends on {name}", out.name);
            }
        }
    }

    #[test]
    fn zero_partials_are_bit_identical_to_the_unlinearised_physics() {
        // the FMI path (all 32 partials at their start 0) against the physics stepped
        // directly without any linearisation: same bits
        let setup = |s: &mut Store| {
            s.set_real(SUPPORT_STIFFNESS, 1e8);
            s.set_real(GUIDE_STIFFNESS, 1e6);
        };
        let mut u = Harness::<CrankTrainUnit>::new(setup).unwrap();
        let mut store = Store::from_spec(&CrankTrainUnit::spec());
        setup(&mut store);
        let mut sim = CrankTrain::new(params_from_store(&store, &Ctx::new("direct")).unwrap(), tolerances(&store).unwrap()).unwrap();
        let dt = 0.1f64.to_radians() / 188.5;
        for i in 0..40 {
            u.store.set_real(F_GAS, 8e3 + 50.0 * i as f64);
            u.store.set_real(MB1_FY, -300.0);
            u.store.set_real(SKIRT_F_TT, 30.0);
            u.store.set_input_derivative(MB2_FX, 1, 1e4);
            let path = load_path(&u.store);
            u.step(dt).unwrap();
            sim.step(dt, &path).unwrap();
            assert_eq!(u.unit.sim.lin, Linearisation::default());
            for k in 0..7 {
                assert_eq!(u.unit.sim.q[k].to_bits(), sim.q[k].to_bits(), "step {i} q[{k}]");
                assert_eq!(u.unit.sim.v[k].to_bits(), sim.v[k].to_bits(), "step {i} v[{k}]");
            }
        }
    }

    #[test]
    fn explicit_film_coupling_diverges_and_the_interface_jacobian_keeps_it_stable() {
        // A 2e9 N/m, 1.2e7 N s/m support passed as a held force input.
        // Explicit ZOH is unstable once h c / m_eff > 2 (m_eff ~ 50 kg per journal:
        // h > ~8 us); at 20 us it must diverge, while the exact interface Jacobian
        // (-k, -c) turns the coupling into the internal spring-damper and must
        // reproduce the internally sprung reference run.
        let h = 20e-6;
        let steps = 150;
        let reference = support_run(Support::Internal, h, steps);
        let explicit = support_run(Support::Explicit, h, steps);
        let jacobian = support_run(Support::Jacobian, h, steps);
        assert_eq!(reference.len(), steps);
        assert!(reference.iter().all(|x| x.is_some()));
        let a0 = 5e-6;
        let ref_max = reference.iter().flatten().map(amplitude).fold(0.0, f64::max);
        assert!(ref_max < 2.0 * a0, "reference stays on the clearance scale: {ref_max:e}");
        // explicit: leaves the clearance scale (or fails) within the run
        let blown = explicit.last().unwrap().is_none() || amplitude(explicit.last().unwrap().as_ref().unwrap()) > 1e3 * a0;
        assert!(blown, "explicit exchange at {h:e} s should diverge: {:?}", explicit.last());
        // the explicit amplitude grows step over step once the instability has set in
        let amps: Vec<f64> = explicit.iter().flatten().map(amplitude).collect();
        assert!(amps.len() >= 4 && amps[amps.len() - 1] > 10.0 * amps[amps.len() - 3], "{amps:?}");
        // Jacobian: stable, and matches the reference to well below the integrator tolerance scale
        assert_eq!(jacobian.len(), steps);
        let mut worst = 0.0f64;
        for (r, j) in reference.iter().zip(&jacobian) {
            let (r, j) = (r.unwrap(), j.expect("linearised run failed"));
            for k in 0..4 {
                worst = worst.max((r[k] - j[k]).abs());
            }
        }
        assert!(worst < 1e-3 * a0, "linearised vs internal spring: {worst:e} m");
        eprintln!("explicit amplitudes {amps:?} ({} steps); linearised vs reference: {worst:e} m", explicit.len());
    }

    #[test]
    fn explicit_film_coupling_is_stable_at_small_steps() {
        // the same explicit exchange at 2 us (h c / m_eff ~ 0.5) stays bounded:
        // the divergence above is the macro step, not the setup
        let run = support_run(Support::Explicit, 2e-6, 300);
        assert_eq!(run.len(), 300);
        assert!(run.iter().all(|x| x.is_some_and(|x| amplitude(&x) < 1e-5)), "{:?}", run.last());
    }

    #[test]
    fn skirt_partials_map_through_the_edge_jacobians() {
        // ideal bearings, the piston floating laterally. Reference: the unit's lateral
        // guide springs (k, c at each edge). Split: the top edge spring passed as the
        // thrust-side force f_tt = k e_top + c de_top (pushes -X), the bottom one as
        // the anti-thrust force f_ba = -k e_bot - c de_bot (pushes +X), from the
        // previous outputs, with their exact partials: the runs must agree.
        let (k, c) = (1e8, 1e4);
        let run = |split: bool| {
            let mut u = Harness::<CrankTrainUnit>::new(|s| {
                s.set_boolean(IDEAL_BEARINGS, true);
                if !split {
                    s.set_real(GUIDE_STIFFNESS, k);
                    s.set_real(GUIDE_DAMPING, c);
                }
            })
            .unwrap();
            let mut out = Vec::new();
            for _ in 0..200 {
                u.store.set_real(F_GAS, 5e3);
                if split {
                    let (e_top, e_bot, de_top, de_bot) = (u.store.real(PISTON_E_TOP), u.store.real(PISTON_E_BOT), u.store.real(PISTON_DE_TOP), u.store.real(PISTON_DE_BOT));
                    u.store.set_real(SKIRT_F_TT, k * e_top + c * de_top);
                    u.store.set_real(SKIRT_F_BA, -k * e_bot - c * de_bot);
                    u.store.set_real(SKIRT_F_TT__D_PISTON_E_TOP, k);
                    u.store.set_real(SKIRT_F_TT__D_PISTON_DE_TOP, c);
                    u.store.set_real(SKIRT_F_BA__D_PISTON_E_BOT, -k);
                    u.store.set_real(SKIRT_F_BA__D_PISTON_DE_BOT, -c);
                }
                u.step(20e-6).unwrap();
                out.push([u.store.real(PISTON_E_TOP), u.store.real(PISTON_E_BOT)]);
            }
            out
        };
        let (reference, split) = (run(false), run(true));
        let scale = reference.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 1e-7, "the piston must move laterally: {scale:e}");
        let worst = reference.iter().zip(&split).map(|(r, s)| (r[0] - s[0]).abs().max((r[1] - s[1]).abs())).fold(0.0, f64::max);
        assert!(worst < 1e-4 * scale, "split vs guide springs: {worst:e} of {scale:e}");
        eprintln!("skirt split vs guide: {worst:e} of {scale:e}");
    }

    #[test]
    fn bending_variables_are_declared_and_report_the_pin_deflection() {
        // the two bending outputs come from the state; two parameters
        let spec = CrankTrainUnit::spec();
        for name in ["crank_bending_1", "crank_bending_2"] {
            let v = spec.find(name).unwrap_or_else(|| panic!("{name} missing"));
            assert_eq!(v.causality, fmu_export::Causality::Output, "{name}");
            assert_eq!(v.depends_on, Some(vec![]), "{name} must come from the state");
        }
        let store = Store::from_spec(&spec);
        assert!(store.boolean(CRANK_BENDING));
        assert_eq!(store.real(BENDING_DAMPING_RATIO), 0.01);
        // rigid default: no bending. Flexible on stiff spring bearings at rest (TDC), gas
        // force F on the (ideally guided) piston: statics of the mode in the mean-axis
        // frame, k_1 b_1 = Q_1 = -F u_pin + (F/2) (u_mb1 + u_mb2) (the journals at -/+70 mm
        // share F equally, the pin at z = 0; u = the mode's y deflections 1, 0.0228,
        // 0.0956 of CRANK_BENDING_MODES), k_1 = m_1 (2 pi f_1)^2. The step load rings
        // about the static value; its mean over 40 ms (~16 periods) is within ~1 % of it.
        let setup = |flexible: bool| {
            move |s: &mut Store| {
                s.set_real(SUPPORT_STIFFNESS, 2e9);
                s.set_real(SUPPORT_DAMPING, 1.2e7);
                s.set_boolean(IDEAL_PISTON_GUIDE, true);
                s.set_boolean(FLEXIBLE, flexible);
                s.set_real(SPEED_INITIAL, 0.0);
                s.set_boolean(GRAVITY, false);
            }
        };
        let f = 5e3;
        let mode = &physics::model::CRANK_BENDING_MODES[0];
        let k1 = mode.modal_mass * (2.0 * std::f64::consts::PI * mode.frequency_hz).powi(2);
        let expected = (-f * mode.crank_pin[1] + 0.5 * f * (mode.main_front[1] + mode.main_rear[1])) / k1;
        for flexible in [false, true] {
            let mut h = Harness::<CrankTrainUnit>::new(setup(flexible)).unwrap();
            h.store.set_real(F_GAS, f);
            let steps = 2000;
            let mut mean = 0.0;
            for _ in 0..steps {
                h.step(2e-5).unwrap();
                mean += h.store.real(CRANK_BENDING_1) / steps as f64;
            }
            let b1 = h.store.real(CRANK_BENDING_1);
            if flexible {
                assert!((mean / expected - 1.0).abs() < 0.03, "mean b1 = {mean:e} vs static {expected:e}");
                assert_eq!(h.unit.sim.q[physics::model::B1], b1);
                eprintln!("gas force {f} N: mean crank_bending_1 {mean:e} m, static {expected:e} m");
            } else {
                assert_eq!((b1, h.store.real(CRANK_BENDING_2)), (0.0, 0.0));
            }
        }
        let e = Harness::<CrankTrainUnit>::new(|s| {
            s.set_boolean(FLEXIBLE, true);
            s.set_real(BENDING_DAMPING_RATIO, -0.1);
        })
        .err()
        .unwrap();
        assert!(e.to_string().contains("bending_damping_ratio"), "{e}");
    }

    #[test]
    fn conrod_bending_variables_are_declared_and_report_the_rod_mode() {
        // the rod's swing-plane mode; output from the state, two parameters
        let spec = CrankTrainUnit::spec();
        let v = spec.find("conrod_deflection").expect("conrod_deflection missing");
        assert_eq!(v.causality, fmu_export::Causality::Output);
        assert_eq!(v.depends_on, Some(vec![]), "conrod_deflection must come from the state");
        let store = Store::from_spec(&spec);
        assert!(store.boolean(CONROD_BENDING));
        assert_eq!(store.real(CONROD_DAMPING_RATIO), 0.01);
        let p = params_from_store(&store, &Ctx::new("t")).unwrap();
        assert!(p.conrod_bending && p.conrod_damping_ratio == 0.01);
        // a running floating engine (1800 rpm, film-like springs, gas force): the rigid
        // default reports 0; the flexible one reports its rod coordinate, which the rod's
        // whipping moves; with conrod_bending = false it stays 0
        let setup = |flexible: bool, rod: bool| {
            move |s: &mut Store| {
                s.set_real(SUPPORT_STIFFNESS, 2e9);
                s.set_real(SUPPORT_DAMPING, 1.2e7);
                s.set_real(GUIDE_STIFFNESS, 1e7);
                s.set_real(GUIDE_DAMPING, 2e4);
                s.set_boolean(FLEXIBLE, flexible);
                s.set_boolean(CONROD_BENDING, rod);
            }
        };
        for (flexible, rod) in [(false, true), (true, false), (true, true)] {
            let mut h = Harness::<CrankTrainUnit>::new(setup(flexible, rod)).unwrap();
            h.store.set_real(F_GAS, 8e3);
            let mut max = 0.0f64;
            for _ in 0..100 {
                h.step(0.1f64.to_radians() / 188.5).unwrap();
                let c = h.store.real(CONROD_DEFLECTION);
                assert_eq!(c, h.unit.sim.q[physics::model::RB]);
                max = max.max(c.abs());
            }
            if flexible && rod {
                assert!(max > 1e-8 && max < 1e-4, "rod deflection {max:e} m");
            } else {
                assert_eq!(max, 0.0);
            }
        }
        let e = Harness::<CrankTrainUnit>::new(|s| {
            s.set_boolean(FLEXIBLE, true);
            s.set_real(CONROD_DAMPING_RATIO, -0.1);
        })
        .err()
        .unwrap();
        assert!(e.to_string().contains("conrod_damping_ratio"), "{e}");
    }

    #[test]
    fn flexible_parameter_adds_the_flywheel_twist() {
        // rigid default: the flywheel turns with the throw
        let mut r = Harness::<CrankTrainUnit>::new(|s| s.set_boolean(IDEAL_BEARINGS, true)).unwrap();
        r.store.set_real(MB1_TORQUE, 100.0);
        r.step(1e-4).unwrap();
        assert_eq!(r.store.real(FLYWHEEL_TWIST), 0.0);
        // flexible: a 100 N m torque step at the throw, from rest at TDC. Two-inertia
        // model (crank side I_c, flywheel I_f, shaft stiffness k, modal damping zeta of
        // the reduced inertia): the twist is the step response of a damped oscillator,
        // static value s = T I_f / (k (I_c + I_f)) (about 1.5e-4 rad),
        // |twist(t)| = s (1 - e^(-zeta w t) (cos w_d t + zeta / sqrt(1 - zeta^2) sin w_d t)),
        // w^2 = k (I_c + I_f) / (I_c I_f). I_c: the crankshaft about its axis plus the rod
        // at TDC (the big end moves across the cylinder with the pin, the small end is at
        // rest to first order: m_r (1 - a/L)^2 r^2 + I_r r^2 / L^2; the piston does not
        // move to first order). The crank turns 1e-4 rad in the 2 ms, which changes I_c
        // by O(1e-8); gravity has no moment at TDC. Tolerance 5e-3 of s (observed:
        // 2e-3 near the end of the first period, a phase drift of the two-inertia
        // equivalent against the unit's full mechanism, whose rod and piston inertia
        // is not exactly a constant I_c); the old check accepted a factor 4 band.
        let mut f = Harness::<CrankTrainUnit>::new(|s| {
            s.set_boolean(IDEAL_BEARINGS, true);
            s.set_boolean(IDEAL_PISTON_GUIDE, true);
            s.set_boolean(FLEXIBLE, true);
            s.set_real(SPEED_INITIAL, 0.0);
        })
        .unwrap();
        let p = f.unit.sim.params.clone();
        let rod = p.crank_radius.powi(2) * (p.conrod_mass * (1.0 - p.conrod_com_from_big_end / p.conrod_length).powi(2) + p.conrod_inertia / p.conrod_length.powi(2));
        let (ic, iflw, k, zeta) = (p.crankshaft_axis_inertia() + rod, p.flywheel_inertia[2], p.torsion_stiffness, p.torsion_damping_ratio);
        let torque = 100.0;
        let s_static = torque * iflw / (k * (ic + iflw));
        let wn = (k * (ic + iflw) / (ic * iflw)).sqrt();
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        f.store.set_real(MB1_TORQUE, torque);
        let mut max_twist = 0.0f64;
        for i in 1..=100 {
            f.step(2e-5).unwrap();
            let t = i as f64 * 2e-5;
            let expected = s_static * (1.0 - (-zeta * wn * t).exp() * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()));
            let twist = f.store.real(FLYWHEEL_TWIST).abs();
            assert!((twist - expected).abs() < 5e-3 * s_static, "t {t}: twist {twist:e} vs two-inertia {expected:e}");
            max_twist = max_twist.max(twist);
        }
        assert!((s_static / 1.5e-4 - 1.0).abs() < 0.05, "static twist {s_static:e}");
        assert!(max_twist > 1.9 * s_static, "the step overshoots to about twice the static twist: {max_twist:e} of {s_static:e}");
        assert!(f.store.real(FLYWHEEL_OMEGA) != f.store.real(OMEGA));
        // a non-axisymmetric flywheel is refused with flexible torsion
        let e = Harness::<CrankTrainUnit>::new(|s| {
            s.set_boolean(FLEXIBLE, true);
            // admissible (Ixx + Iyy > Izz) but not axisymmetric
            s.set_real(FLYWHEEL_IYY, 1.4);
        })
        .err()
        .unwrap();
        assert!(e.to_string().contains("flywheel_iyy"), "{e}");
    }
}
