//! The rigid model (and the torsion-only flexible model on ideal bearings) is
//! bit-identical to the crank train before the bending modes were added (issue 8):
//! the expected bits below were recorded with the previous code (N = 8
//! coordinates, no bending), release and dev profiles alike, by this same run.

use crank_train::physics::model::{Params, B1, B2};
use crank_train::physics::sim::CrankTrain;

mod common;

/// [`common::snapshot_run`], the first eight coordinates (the pre-bending model's).
fn run(p: Params) -> ([u64; 8], [u64; 8], u32, CrankTrain) {
    let (q, v, evals, ct) = common::snapshot_run(p);
    (q[..8].try_into().unwrap(), v[..8].try_into().unwrap(), evals, ct)
}

#[test]
fn rigid_floating_run_is_bit_identical_to_the_pre_bending_model() {
    // rigid default (flexible = false) floating on film-like springs, piston on guide springs
    let mut p = Params::e6();
    p.support_stiffness = 2e9;
    p.support_damping = 1.2e7;
    p.guide_stiffness = 1e7;
    p.guide_damping = 2e4;
    let (q, v, evals, ct) = run(p);
    let q_rec = [
        0x3fe0c2af04febc89, 0xbe82af93a9f5ca03, 0x3e9f401f450bd998, 0x3eb97fcc1c165ea9, 0x3e4e74275d5a5a18, 0x3efedbc66cae22e3, 0xbf4003c2ec90e7d1, 0x0000000000000000,
    ];
    let v_rec = [
        0x40679606c5816051, 0xbf183d1676ea07e7, 0x3f1cb5c50fb1dd34, 0x3f3c2152bda11d50, 0x3ec563c0bd9ff6c8, 0x3f96c7c63bd9d42c, 0xbfd475e5b4c4a2d2, 0x0000000000000000,
    ];
    assert_eq!(q, q_rec);
    assert_eq!(v, v_rec);
    assert_eq!(evals, 1945);
    assert_eq!((ct.q[B1], ct.q[B2], ct.v[B1], ct.v[B2]), (0.0, 0.0, 0.0, 0.0));
}

#[test]
fn torsion_only_flexible_run_on_ideal_bearings_is_bit_identical() {
    // flexible = true on ideal bearings: the bending modes are locked (the bearings hold
    // the frame), so the run is the torsion-only model of before, bit for bit
    let mut p = Params::e6();
    p.ideal_bearings = true;
    p.flexible = true;
    p.guide_stiffness = 1e6;
    assert!(!p.bending_active());
    let (q, v, evals, _) = run(p);
    let q_rec = [0x3fe0c714aa130c17, 0, 0, 0, 0, 0x3f414413d12f8f15, 0xbf73420625371ace, 0xbf41f9c5e8549472];
    let v_rec = [0x406797ad87c87096, 0, 0, 0, 0, 0x3fe1f9d08235bb04, 0xc0224c869180bfd4, 0xbfad1dbaf551b0cb];
    assert_eq!(q, q_rec);
    assert_eq!(v, v_rec);
    assert_eq!(evals, 1443);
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
