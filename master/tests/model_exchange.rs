//! A wrapped model-exchange unit through the `Instance` calls the algorithm
//! makes: its rollback is exact. The Reference FMUs BouncingBall and VanDerPol
//! (BSD-2) built for FMI 2.0 (`COSIM_REFERENCE_FMUS`) and FMI 3.0
//! (`COSIM_REFERENCE_FMUS3`); without them these tests fail, saying so.

use cosim::fmi::me::MeSettings;
use cosim::fmi::{Fmu, Instance};
use cosim::me::Method;
use std::path::PathBuf;

/// `model` built for FMI 2.0 and for FMI 3.0, with the prefix of the version's call names.
fn both_versions(model: &str) -> [(PathBuf, &'static str); 2] {
    [("COSIM_REFERENCE_FMUS", "fmi2"), ("COSIM_REFERENCE_FMUS3", "fmi3")].map(|(var, v)| {
        let dir = std::env::var_os(var).map(PathBuf::from).unwrap_or_else(|| {
            panic!("{var} is not set: it names the folder of the Reference FMUs built for FMI {} (`.ci/run` sets it)", if v == "fmi3" { "3.0" } else { "2.0" })
        });
        (dir.join(format!("{model}.fmu")), v)
    })
}

#[test]
fn restoring_a_saved_state_repeats_the_steps_bit_for_bit_across_a_bounce() {
    std::env::set_var("COSIM_CACHE_DIR", std::env::temp_dir().join("cosim-me-rollback-cache"));
    for ((path, v), method) in both_versions("BouncingBall").into_iter().flat_map(|p| [(p.clone(), Method::Rk45), (p, Method::Bdf)]) {
        let fmu = Fmu::load(&path).unwrap();
        let me = MeSettings { method, rtol: 1e-8, atol: 1e-10 };
        let mut b = Instance::new_local(fmu.clone(), "ball", false, Some(me)).unwrap();
        assert!(b.can_roll_back());
        b.setup_experiment(None, 0.0, Some(3.0)).unwrap();
        b.enter_initialization_mode().unwrap();
        b.exit_initialization_mode().unwrap();
        let vrs = [fmu.md.find("h").unwrap().vr, fmu.md.find("v").unwrap().vr];
        let mut hv = [0.0; 2];
        b.do_step(0.0, 0.2).unwrap();
        b.save_state(0).unwrap();
        // Two steps across the first bounce (t = sqrt(2 / 9.81) = 0.4515 s), a
        // rollback, the same two steps again.
        let mut first = Vec::new();
        for (t, h) in [(0.2, 0.3), (0.5, 0.25)] {
            b.do_step(t, h).unwrap();
            b.get_real(&vrs, &mut hv).unwrap();
            first.push(hv);
        }
        assert!(first[0][1] > 0.0, "{method:?}: the ball has bounced by t = 0.5 s: {first:?}");
        b.restore_state(0).unwrap();
        for (k, (t, h)) in [(0.2, 0.3), (0.5, 0.25)].into_iter().enumerate() {
            b.do_step(t, h).unwrap();
            b.get_real(&vrs, &mut hv).unwrap();
            assert_eq!(hv.map(f64::to_bits), first[k].map(f64::to_bits), "{method:?} step {k}: {hv:?} against {:?}", first[k]);
        }
        let events = b.stats.count(&format!("{v}EnterEventMode"));
        assert_eq!(events, Some(2), "{v} {method:?}: one bounce, taken twice");
        b.terminate().unwrap();
    }
}

/// The `bdf` solver's history (differences, order, step, Jacobian, LU) goes on
/// from one communication point to the next and is part of the saved state:
/// VanDerPol (mu = 1, the Reference FMU) over 40 steps of 0.1 s straight, and
/// again with a detour (save at t = 1 s, five steps of other sizes, restore)
/// gives the same states, bit for bit, at every point after the restore. A
/// restore that restarted the solver, or kept the detour's history, would not.
#[test]
fn a_rollback_restores_the_bdf_history_bit_for_bit() {
    std::env::set_var("COSIM_CACHE_DIR", std::env::temp_dir().join("cosim-me-rollback-cache"));
    for (path, v) in both_versions("VanDerPol") {
    let fmu = Fmu::load(&path).unwrap();
    let vrs = [fmu.md.find("x0").unwrap().vr, fmu.md.find("x1").unwrap().vr];
    let start = || {
        let me = MeSettings { method: Method::Bdf, rtol: 1e-6, atol: 1e-8 };
        let mut u = Instance::new_local(fmu.clone(), "vdp", false, Some(me)).unwrap();
        u.setup_experiment(None, 0.0, Some(4.0)).unwrap();
        u.enter_initialization_mode().unwrap();
        u.exit_initialization_mode().unwrap();
        u
    };
    let h = 0.1;
    let states = |u: &mut Instance, from: usize, to: usize| -> Vec<[u64; 2]> {
        let mut out = Vec::new();
        for k in from..to {
            u.do_step(k as f64 * h, h).unwrap();
            let mut x = [0.0; 2];
            u.get_real(&vrs, &mut x).unwrap();
            out.push(x.map(f64::to_bits));
        }
        out
    };
    let mut a = start();
    let straight = states(&mut a, 0, 40);
    let mut b = start();
    assert_eq!(states(&mut b, 0, 10), straight[..10]);
    b.save_state(0).unwrap();
    let mut t = 1.0;
    for dt in [0.07, 0.13, 0.05, 0.21, 0.3] {
        b.do_step(t, dt).unwrap();
        t += dt;
    }
    b.restore_state(0).unwrap();
    let again = states(&mut b, 10, 40);
    for (k, (x, y)) in again.iter().zip(&straight[10..]).enumerate() {
        assert_eq!(x, y, "{v}: t = {} s: after the rollback {:?}, straight {:?}", (k + 11) as f64 * h, x.map(f64::from_bits), y.map(f64::from_bits));
    }
    }
}
