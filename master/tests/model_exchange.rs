//! A wrapped model-exchange unit through the `Instance` calls the algorithm
//! makes: its rollback is exact. The Reference FMUs BouncingBall and VanDerPol
//! (BSD-2) built for FMI 2.0 (`COSIM_REFERENCE_FMUS`) and FMI 3.0
//! (`COSIM_REFERENCE_FMUS3`); without them these tests fail, saying so.
//! An FMI 3.0 model-exchange FMU with array states (the C fixture
//! `tests/data/array_me`, built with cc) gets its own directional
//! derivatives as the Jacobian, asked for whole arrays.

use cosim::fmi::me::MeSettings;
use cosim::fmi::{Fmu, Instance};
use cosim::me::Method;
use std::path::{Path, PathBuf};

mod common;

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

/// The C fixture `tests/data/array_me` (x' = A x + u, y = x + u, arrays of 2;
/// FMI 3.0 model exchange) as an FMU folder `dir/name`, its description
/// changed by `edit`.
fn array_me(dir: &Path, name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/array_me");
    let fmu = dir.join(name);
    let (platform, ext) = cosim::fmi::import::platform3();
    let bin = fmu.join("binaries").join(platform);
    std::fs::create_dir_all(&bin).unwrap();
    let md = std::fs::read_to_string(src.join("modelDescription.xml")).unwrap();
    std::fs::write(fmu.join("modelDescription.xml"), edit(&md)).unwrap();
    common::cc(&bin.join(format!("array_me.{ext}")), &[src.join("array_me.c")], &[]);
    fmu
}

/// One run of array_me as model exchange (bdf, rtol 1e-8) over 20 steps of
/// 0.1 s: the states at each communication point, the unit's solver counters
/// and its count of `fmi3GetDirectionalDerivative` calls.
fn run_array_me(fmu: &Path, ask: impl FnOnce(&mut Instance, &cosim::fmi::ModelDescription)) -> (Vec<[f64; 2]>, cosim::me::Stats, u64) {
    let fmu = Fmu::load(fmu).unwrap();
    let me = MeSettings { method: Method::Bdf, rtol: 1e-8, atol: 1e-10 };
    let mut u = Instance::new_local(fmu.clone(), "a", false, Some(me)).unwrap();
    u.setup_experiment(None, 0.0, Some(2.0)).unwrap();
    u.enter_initialization_mode().unwrap();
    u.exit_initialization_mode().unwrap();
    ask(&mut u, &fmu.md);
    let x = [fmu.md.find("x[1]").unwrap().var_ref(), fmu.md.find("x[2]").unwrap().var_ref()];
    let mut states = Vec::new();
    for k in 0..20 {
        u.do_step(k as f64 * 0.1, 0.1).unwrap();
        let mut v = [0.0; 2];
        u.get_real(&x, &mut v).unwrap();
        states.push(v);
    }
    let stats = u.me_stats().unwrap();
    let calls = u.stats.count("fmi3GetDirectionalDerivative").unwrap_or(0);
    u.terminate().unwrap();
    (states, stats, calls)
}

#[test]
fn fmi3_array_states_get_the_fmus_jacobian_not_finite_differences() {
    std::env::set_var("COSIM_CACHE_DIR", std::env::temp_dir().join("cosim-me-array-cache"));
    let dir = tempfile::tempdir().unwrap();
    let fmu = array_me(dir.path(), "array_me", str::to_string);
    let (states, stats, calls) = run_array_me(&fmu, |u, md| {
        let vr = |n: &str| md.find(n).unwrap().var_ref();
        let (dx, x, y, inp) = ([vr("der(x)[1]"), vr("der(x)[2]")], [vr("x[1]"), vr("x[2]")], [vr("y[1]"), vr("y[2]")], [vr("u[1]"), vr("u[2]")]);
        // The Jacobian d(der x)/dx, column by column, is the description's
        // A = [[-1, 1], [0, -2]] (start="-1 1 0 -2", row-major), exactly: the
        // model is linear and the FMU's derivative is analytic.
        let mut col = [0.0; 2];
        for (j, a) in [[-1.0, 0.0], [1.0, -2.0]].iter().enumerate() {
            u.directional_derivative(&dx, &[x[j]], &[1.0], &mut col).unwrap();
            assert_eq!(col, *a, "column x[{}] of d(der x)/dx", j + 1);
        }
        // Outputs by inputs (what [[coupling]] asks): y = x + u, so dy/du = I;
        // unknowns in another order, a seed of 2 on u[1]: (dy2, dy1) = (0, 2).
        u.directional_derivative(&[y[1], y[0]], &[inp[0]], &[2.0], &mut col).unwrap();
        assert_eq!(col, [0.0, 2.0]);
    });
    // Every Jacobian the solver took is the FMU's: one call per state column
    // (2 per Jacobian) besides the 3 asked above, and no finite differences.
    assert!(stats.jacobians > 0, "{stats:?}");
    assert_eq!(calls, 2 * stats.jacobians + 3, "{stats:?}");
    // x(t) = (2 e^-t - e^-2t, e^-2t) for x' = A x, x(0) = (1, 1), by hand:
    // x2' = -2 x2; x1' = -x1 + e^-2t, whose solution through x1(0) = 1 it is.
    // Measured 2.7e-8 (absolute, states of order 1; rtol 1e-8).
    let mut err: f64 = 0.0;
    for (k, x) in states.iter().enumerate() {
        let t = (k + 1) as f64 * 0.1;
        let exact = [2.0 * (-t).exp() - (-2.0 * t).exp(), (-2.0 * t).exp()];
        err = err.max((x[0] - exact[0]).abs()).max((x[1] - exact[1]).abs());
    }
    eprintln!("array_me with its Jacobian: error {err:e}, {stats:?}, {calls} fmi3GetDirectionalDerivative calls");
    assert!(err < 8e-8, "error {err:e} against the closed form");

    // The same FMU without providesDirectionalDerivatives: finite differences,
    // n + 1 = 3 right-hand sides per Jacobian more.
    let fd = array_me(dir.path(), "array_me_fd", |md| md.replace(r#" providesDirectionalDerivatives="true""#, ""));
    let (_, fd_stats, fd_calls) = run_array_me(&fd, |_, _| ());
    eprintln!("array_me by finite differences: {fd_stats:?}");
    assert_eq!(fd_calls, 0);
    // Measured: 219 right-hand sides (15 of them for its 5 Jacobians) against 199.
    assert!(fd_stats.jacobians > 0 && fd_stats.rhs > stats.rhs, "{fd_stats:?} against {stats:?}");
}

/// The Reference FMU StateSpace (BSD-2, `COSIM_REFERENCE_FMUS3`) as model
/// exchange: its array state x (3 elements, x' = A x + B u with A = B = I and
/// u = (1, 2, 3), its start values) follows the closed form
/// x_i = u_i (e^t - 1) from x(0) = 0. StateSpace declares no
/// `providesDirectionalDerivatives` (its C code has no partial derivatives:
/// its fmi3GetDirectionalDerivative returns an error), so its Jacobian is the
/// finite differences' and no directional derivative is asked for.
#[test]
fn state_space_as_model_exchange_follows_its_closed_form() {
    std::env::set_var("COSIM_CACHE_DIR", std::env::temp_dir().join("cosim-me-array-cache"));
    let dir = std::env::var_os("COSIM_REFERENCE_FMUS3").map(PathBuf::from).expect("COSIM_REFERENCE_FMUS3 is not set: it names the folder of the Reference FMUs built for FMI 3.0 (`.ci/run` sets it)");
    let fmu = Fmu::load(&dir.join("StateSpace.fmu")).unwrap();
    assert!(!fmu.me_provides_directional_derivative());
    let me = MeSettings { method: Method::Bdf, rtol: 1e-8, atol: 1e-10 };
    let mut u = Instance::new_local(fmu.clone(), "ss", false, Some(me)).unwrap();
    u.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    u.enter_initialization_mode().unwrap();
    u.exit_initialization_mode().unwrap();
    let x: Vec<cosim::fmi::VarRef> = (1..=3).map(|i| fmu.md.find(&format!("x[{i}]")).unwrap().var_ref()).collect();
    let mut err: f64 = 0.0;
    for k in 0..10 {
        u.do_step(k as f64 * 0.1, 0.1).unwrap();
        let mut v = [0.0; 3];
        u.get_real(&x, &mut v).unwrap();
        let t = (k + 1) as f64 * 0.1;
        for (i, xi) in v.iter().enumerate() {
            err = err.max((xi - (i + 1) as f64 * t.exp_m1()).abs() / 3.0);
        }
    }
    let stats = u.me_stats().unwrap();
    eprintln!("StateSpace as model exchange: error {err:e} of the scale 3, {stats:?}");
    // Measured 2.3e-8 relative to the scale 3 (rtol 1e-8).
    assert!(err < 7e-8, "error {err:e}");
    assert!(stats.jacobians > 0 && u.stats.count("fmi3GetDirectionalDerivative").is_none(), "{stats:?}");
    u.terminate().unwrap();
}
