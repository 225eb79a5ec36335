//! A wrapped model-exchange unit through the `Instance` calls the algorithm
//! makes: its rollback is exact. The Reference FMU BouncingBall (FMI 2.0,
//! BSD-2) from `COSIM_REFERENCE_FMUS`; without it this test fails, saying so.

use cosim::fmi::me::MeSettings;
use cosim::fmi::{Fmu, Instance};
use cosim::me::Method;
use std::path::PathBuf;

fn bouncing_ball() -> PathBuf {
    let dir = std::env::var_os("COSIM_REFERENCE_FMUS").map(PathBuf::from).expect(
        "COSIM_REFERENCE_FMUS is not set: it names the folder of the Reference FMUs built for FMI 2.0 (`.ci/run` sets it)",
    );
    dir.join("BouncingBall.fmu")
}

#[test]
fn restoring_a_saved_state_repeats_the_steps_bit_for_bit_across_a_bounce() {
    std::env::set_var("COSIM_CACHE_DIR", std::env::temp_dir().join("cosim-me-rollback-cache"));
    let fmu = Fmu::load(&bouncing_ball()).unwrap();
    for method in [Method::Rk45, Method::Bdf] {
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
        let events = b.stats.count("fmi2EnterEventMode");
        assert_eq!(events, Some(2), "{method:?}: one bounce, taken twice");
        b.terminate().unwrap();
    }
}
