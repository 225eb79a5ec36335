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
    // rigid default (flexible = false) floating on film-like springs, piston on guide springs
    let mut p = Params::e6();
    p.support_stiffness = 2e9;
    p.support_damping = 1.2e7;
    p.guide_stiffness = 1e7;
    p.guide_damping = 2e4;
    let (q, v, evals, ct) = run(p);
    let q_rec = [
        0x3fe0c284dd054650, 0xbe4e920246ef4b48, 0x3e84b4c6328952bb, 0x3eb96aaa89dc2975, 0x3e391e934999e8df, 0x3ef176fd82a6b60b, 0xbf349dc83332a43a, 0x0000000000000000,
    ];
    let v_rec = [
        0x4067955ba0300982, 0xbee6724ccd6d9922, 0x3f00eb80340b5dad, 0x3f3c67b04d18e688, 0x3eb4bb31fbf56904, 0x3f8e5a2d5229ee03, 0xbfcbe0d851973d39, 0x0000000000000000,
    ];
    assert_eq!(q, q_rec);
    assert_eq!(v, v_rec);
    assert_eq!(evals, 2009);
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
