//! Bit pins of the rigid model (and of the torsion-only flexible model on ideal
//! bearings) with the E6 defaults, so that any change of their arithmetic shows.
//! Release and dev profiles alike, by this same run.

use crank_train::physics::model::{Params, B1, B2};
use crank_train::physics::sim::CrankTrain;

mod common;

/// [`common::snapshot_run`], the first eight coordinates (the pre-bending model's).
fn run(p: Params) -> ([u64; 8], [u64; 8], u32, CrankTrain) {
    let (q, v, evals, ct) = common::snapshot_run(p);
    (q[..8].try_into().unwrap(), v[..8].try_into().unwrap(), evals, ct)
}

#[test]
fn rigid_floating_run_is_bit_pinned() {
    // rigid default (flexible = false) floating on film-like springs, piston on guide springs.
    // Re-pinned when each macro step began with the step size suggested after the previous
    // one's first internal step (integrator.rs): 2009 -> 1608 evaluations.
    let mut p = Params::e6();
    p.support_stiffness = 2e9;
    p.support_damping = 1.2e7;
    p.guide_stiffness = 1e7;
    p.guide_damping = 2e4;
    let (q, v, evals, ct) = run(p);
    let q_rec = [
        0x3fe0c284dd059b95, 0xbe4e920274317b1b, 0x3e84b4c644edc5c7, 0x3eb96aaa9063024a, 0x3e391ef6b1d0c592, 0x3ef176fd91e2641e, 0xbf349dc83f7ae0b8, 0x0000000000000000,
    ];
    let v_rec = [
        0x4067955ba032931c, 0xbee6723975fb3144, 0x3f00eba65f8e36b8, 0x3f3c67c0f2ec04ab, 0x3eb4b9361372463a, 0x3f8e5a2c67bef171, 0xbfcbe0d88ce252f5, 0x0000000000000000,
    ];
    assert_eq!(q, q_rec);
    assert_eq!(v, v_rec);
    assert_eq!(evals, 1608);
    assert_eq!((ct.q[B1], ct.q[B2], ct.v[B1], ct.v[B2]), (0.0, 0.0, 0.0, 0.0));
}

#[test]
fn torsion_only_flexible_run_on_ideal_bearings_is_bit_pinned() {
    // flexible = true on ideal bearings: the bending modes are locked (the bearings hold
    // the frame), so the run is the torsion-only model
    let mut p = Params::e6();
    p.ideal_bearings = true;
    p.flexible = true;
    p.guide_stiffness = 1e6;
    assert!(!p.bending_active());
    let (q, v, evals, _) = run(p);
    let q_rec = [0x3fe0c68929abcdba, 0, 0, 0, 0, 0x3f34f3df7d337316, 0xbf60f2e97f2c7e0a, 0xbf404819a9b671a2];
    let v_rec = [0x406796b80a0d73be, 0, 0, 0, 0, 0x3fd96be26b5b741a, 0xc01a2a627a1a659b, 0xbfa5fe654b72a255];
    assert_eq!(q, q_rec);
    assert_eq!(v, v_rec);
    assert_eq!(evals, 1454);
}

#[test]
fn torsion_only_switch_keeps_the_bending_locked_on_floating_bearings() {
    // flexible with crank_bending = false on floating bearings: the coordinates stay at 0
    let mut p = Params::e6();
    p.support_stiffness = 2e9;
    p.support_damping = 1.2e7;
    p.guide_stiffness = 1e7;
    p.guide_damping = 2e4;
    p.flexible = true;
    p.crank_bending = false;
    let (_, _, _, ct) = run(p.clone());
    assert_eq!((ct.q[B1], ct.q[B2]), (0.0, 0.0));
    // and with the bending on, the same run deflects the pin (inertia and gas forces)
    p.crank_bending = true;
    let (_, _, _, ct) = run(p);
    assert!(ct.q[B1].abs() > 1e-7, "b1 = {:e}", ct.q[B1]);
}
