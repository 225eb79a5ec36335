//! Model-exchange FMUs as units: the Reference FMUs (FMI 2.0, BSD-2) run
//! through their `<ModelExchange>` interface, integrated by the master
//! (`kind = "model-exchange"`, `solver`, `rtol`, `atol` on the `[[unit]]`),
//! against closed forms and against fmpy's model-exchange runs (CVode).
//! One FMU is made model-exchange-only (its `<CoSimulation>` element removed
//! from an unpacked copy), so it needs no `kind`.
//!
//! The FMUs are built by `.ci/run` into the folder it exports as
//! `COSIM_REFERENCE_FMUS`; without it these tests fail, saying so.

use e2e_tests::me::{analytic_bounces, bounces_seen, fmpy_at, ok_run, run, unit};
use e2e_tests::reference::header;
use e2e_tests::{fmpy_tool, python};
use std::path::{Path, PathBuf};

/// A Reference FMU for FMI 2.0 (`COSIM_REFERENCE_FMUS`).
fn reference_fmu(model: &str) -> PathBuf {
    e2e_tests::me::reference_fmu("COSIM_REFERENCE_FMUS", model)
}

/// An unpacked copy of `model` without its `<CoSimulation>` element: a model-exchange-only FMU.
fn me_only(model: &str, dir: &Path) -> PathBuf {
    e2e_tests::me::me_only(&reference_fmu(model), model, dir)
}

/// fmpy's model-exchange run (CVode to `rtol`) of `model`, output every `h`.
fn fmpy_me(dir: &Path, model: &str, stop: f64, h: f64, rtol: f64, start: &[&str]) -> e2e_tests::Table {
    e2e_tests::me::fmpy_me(dir, &reference_fmu(model), model, stop, h, rtol, start)
}

/// fmpy's CVode right-hand sides (`fmi2GetDerivatives` calls, counted by its
/// call logger) on the FMU (file or unpacked folder) `fmu`, output every `h`.
fn fmpy_rhs(dir: &Path, fmu: &Path, stop: f64, h: f64, rtol: f64, start: &[&str]) -> u64 {
    let out = dir.join("fmpy_count.csv");
    let (stop, h, rtol) = (format!("{stop:?}"), format!("{h:?}"), format!("{rtol:e}"));
    let mut args = vec!["simulate", fmu.to_str().unwrap(), "--stop", &stop, "--step", &h, "--out", out.to_str().unwrap(), "--me", "--rtol", &rtol, "--count-calls"];
    for s in start {
        args.extend(["--start", s]);
    }
    let o = fmpy_tool(&python(), &args);
    let calls: serde_json::Value = o.lines().find_map(|l| l.strip_prefix("CALLS ")).map(|j| serde_json::from_str(j).unwrap()).unwrap_or_default();
    calls["fmi2GetDerivatives"].as_u64().unwrap_or_else(|| panic!("fmpy counted no fmi2GetDerivatives: {o}"))
}

/// Our right-hand sides in a run's summary.
fn our_rhs(sum: &serde_json::Value, unit: &str) -> u64 {
    sum["instances"][unit]["calls"]["fmi2GetDerivatives"].as_u64().unwrap()
}

#[test]
fn bouncing_ball_me_only_bounces_at_the_analytic_times_with_and_without_rollback() {
    let dir = tempfile::tempdir().unwrap();
    let ball = me_only("BouncingBall", dir.path());
    let exact = analytic_bounces();
    assert_eq!(exact.len(), 11, "{exact:?}");
    // Fixed steps: no `kind` needed for a model-exchange-only FMU.
    let (r, sum) = ok_run(dir.path(), "ball", &(header(3.0, 0.01) + &unit("ball", &ball, "solver = \"rk45\"\nrtol = 1e-10\natol = 1e-12")));
    let seen = bounces_seen(&r, "ball");
    // The 11th bounce ends the flight (e^10 v1 = 0.125 > v_min, e^11 v1 = 0.088 < v_min):
    // the ball stays down, no flight to read it from.
    assert_eq!(seen.len(), 10, "{seen:?}");
    // Measured: within 2.6e-11 s of the closed form.
    for (k, (a, b)) in seen.iter().zip(&exact).enumerate() {
        assert!((a - b).abs() < 8e-11, "bounce {}: at {a} s, analytic {b} s", k + 1);
    }
    assert_eq!(sum["instances"]["ball"]["calls"]["fmi2EnterEventMode"], serde_json::json!(11), "{}", sum["instances"]["ball"]);
    // fmpy's CVode run of the same FMU (rtol 1e-8): the same states at the grid,
    // to its tolerance (a bounce 1e-7 s off moves h by ~|v| 1e-7).
    let theirs = fmpy_me(dir.path(), "BouncingBall", 3.0, 0.01, 1e-8, &[]);
    let times = r.col("time");
    for c in ["h", "v"] {
        let (ours, fm) = (r.col(&format!("ball.{c}")), fmpy_at(&theirs, c, &times));
        for (k, (a, b)) in ours.iter().zip(&fm).enumerate() {
            assert!((a - b).abs() < 1e-5, "{c} at t = {}: ours {a}, fmpy {b}", times[k]);
        }
    }
    // With error control the master locates the jumps of v (connected to a CS
    // Feedthrough) by rejected steps and rollbacks of the ME unit
    // (fmi2SetFMUstate plus the wrapper's own state); the bounce times stay.
    let ft = reference_fmu("Feedthrough");
    let ctl = "[simulation]\nstop_time = 3.0\n\n[algorithm]\nkind = \"jacobi\"\nextrapolation = 1\nstep = 0.01\nrtol = 1e-4\natol = 1e-6\nmin_step = 1e-6\njump_resolution = 1e-4\n";
    let s = format!(
        "{ctl}{}{}\n[[connection]]\nfrom = \"ball.v\"\nto = \"ft.Float64_continuous_input\"\n",
        unit("ball", &ball, "solver = \"rk45\"\nrtol = 1e-10\natol = 1e-12"),
        unit("ft", &ft, "")
    );
    let (r, sum) = ok_run(dir.path(), "ball_ctl", &s);
    assert!(sum["rejected_steps"].as_u64().unwrap() > 0, "{sum}");
    assert!(sum["instances"]["ball"]["calls"]["fmi2SetFMUstate"].as_u64().unwrap() > 0, "{}", sum["instances"]["ball"]);
    let seen = bounces_seen(&r, "ball");
    // Measured: the same 10 bounces, within 2.8e-11 s of the closed form.
    assert_eq!(seen.len(), 10, "{seen:?}");
    for (a, b) in seen.iter().zip(&exact) {
        assert!((a - b).abs() < 9e-11, "with rollbacks: bounce at {a} s, analytic {b} s");
    }
}

/// A model-exchange unit with the default solver (`bdf`) and the default `atol`
/// (`1e-3 rtol` times each state's nominal): the largest error at the
/// communication points over the scale of the solution, in units of `rtol`,
/// against `exact`; and its right-hand sides.
#[allow(clippy::too_many_arguments)]
fn default_solver_run(dir: &Path, name: &str, fmu: &Path, stop: f64, h: f64, rtol: f64, col: &str, exact: impl Fn(f64) -> f64, scale: f64) -> (f64, u64) {
    let extra = format!("kind = \"model-exchange\"\nrtol = {rtol:e}");
    let (r, sum) = ok_run(dir, name, &(header(stop, h) + &unit("u", fmu, &extra)));
    let err = r.col("time").iter().zip(r.col(&format!("u.{col}"))).map(|(t, x)| (x - exact(*t)).abs()).fold(0.0, f64::max) / scale / rtol;
    (err, our_rhs(&sum, "u"))
}

/// Issue #35's target for the default solver: within 10 rtol of the scale, and at
/// most twice the right-hand sides of fmpy's CVode (`theirs`, on the same FMU,
/// rtol and grid, with fmpy's `atol = rtol` times the nominals); `err` also
/// within 3 times its `measured` figure.
fn assert_target(case: &str, err: f64, measured: f64, rhs: u64, theirs: Option<u64>) {
    eprintln!("{case}: error {err:.2} rtol, {rhs} right-hand sides, CVode {theirs:?}");
    assert!(err < 10.0f64.min(3.0 * measured), "{case}: error {err} rtol of the scale (measured {measured})");
    if let Some(theirs) = theirs {
        assert!(rhs <= 2 * theirs, "{case}: {rhs} right-hand sides, CVode {theirs}");
    }
}

#[test]
fn the_default_solver_meets_its_tolerance_at_cvodes_cost_on_a_lag_with_a_step() {
    // tests/data/lag_me: M v' + B v = f, f steps from 0 to F at t = 0.1 s (a state
    // event), M = 1, B = 10, F = 10: v = (F / B) (1 - exp(-(B / M) (t - 0.1))) after
    // the step (closed form), scale F / B = 1.
    let dir = tempfile::tempdir().unwrap();
    let lag = e2e_tests::c_fmu(dir.path(), "lag_me");
    let exact = |t: f64| if t < 0.1 { 0.0 } else { 1.0 - (-10.0 * (t - 0.1)).exp() };
    // (rtol, communication step, stop time, our measured error in rtol). Measured
    // (book/src/explanation/model-exchange-solver.md): ours 0.40, 0.38, 0.17, 1.02,
    // 0.97 rtol with 114, 114, 157, 200, 200 right-hand sides; fmpy's CVode 6.4, 6.6,
    // 2.4, 24.7, 22.1 rtol with 116, 107, 167, 172, 170. Before the history was kept
    // (issue #35, an OpenModelica FMU of the same lag): 96 and 629 rtol at 1 ms.
    for (rtol, h, stop, measured) in [(1e-6, 1e-3, 1.0, 0.40), (1e-6, 0.1, 1.0, 0.38), (1e-6, 1.0, 10.0, 0.17), (1e-8, 1e-3, 1.0, 1.02), (1e-8, 0.1, 1.0, 0.97)] {
        let (err, rhs) = default_solver_run(dir.path(), &format!("lag{rtol:e}_{h}"), &lag, stop, h, rtol, "v", exact, 1.0);
        let theirs = fmpy_rhs(dir.path(), &lag, stop, h, rtol, &[]);
        assert_target(&format!("lag rtol {rtol:e}, h {h}"), err, measured, rhs, Some(theirs));
    }
}

/// The solver steps past communication points (CVODE's CV_NORMAL), but never
/// past the stop time the FMU was told: the lag with `strict_stop` refuses
/// `fmi2SetTime` after it, as FMI 2.0.4 allows. Before the bound the run failed
/// there (seen); fmpy's CVode fails on the same FMU.
#[test]
fn the_solver_never_evaluates_an_fmu_after_its_announced_stop_time() {
    let dir = tempfile::tempdir().unwrap();
    let lag = e2e_tests::c_fmu(dir.path(), "lag_me");
    for (stop, h) in [(1.0, 1e-3), (0.95, 0.1)] {
        let extra = "kind = \"model-exchange\"\nrtol = 1e-8\natol = 1e-8\n[unit.parameters]\nstrict_stop = true";
        let (r, _) = ok_run(dir.path(), &format!("strict{stop}"), &(header(stop, h) + &unit("u", &lag, extra)));
        let (t, v) = (r.col("time"), r.col("u.v"));
        let exact = 1.0 - (-10.0 * (stop - 0.1)).exp();
        // Measured: within 2 rtol of the closed form at the stop time.
        assert!((t[t.len() - 1] - stop).abs() < 1e-12 && (v[v.len() - 1] - exact).abs() < 6e-8, "t = {}, v = {} (closed form {exact})", t[t.len() - 1], v[v.len() - 1]);
    }
}

#[test]
fn dahlquist_meets_its_tolerance_at_cvodes_cost_at_every_communication_step() {
    let dir = tempfile::tempdir().unwrap();
    let dq = reference_fmu("Dahlquist");
    // x' = -k x, x(0) = 1, k = 1 (start values): x = exp(-t) (closed form), 0..10 s,
    // scale 1. The default solver at communication steps from 1 ms to 1 s (at 10 s
    // the one point has x = 4.5e-5, nothing to see at the scale). Measured: (rtol,
    // step, error in rtol); right-hand sides 79, 123, 291 at rtol 1e-4, 1e-6, 1e-8 on
    // every grid, fmpy's CVode 75-76, 99-102, 159-165 with 1.1-11.8, 3.1-4.7,
    // 7.6-10.9 rtol; before the history was kept (issue #35): 11, 113, 103 rtol.
    let measured = [
        (1e-4, 1e-3, 2.07),
        (1e-4, 1e-2, 2.06),
        (1e-4, 0.1, 2.05),
        (1e-4, 1.0, 0.99),
        (1e-6, 1e-3, 0.71),
        (1e-6, 1e-2, 0.71),
        (1e-6, 0.1, 0.71),
        (1e-6, 1.0, 0.71),
        (1e-8, 1e-3, 1.78),
        (1e-8, 1e-2, 1.76),
        (1e-8, 0.1, 0.94),
        (1e-8, 1.0, 0.16),
    ];
    for (rtol, h, measured) in measured {
        let (err, rhs) = default_solver_run(dir.path(), &format!("dq{rtol:e}_{h}"), &dq, 10.0, h, rtol, "x", |t| (-t).exp(), 1.0);
        // CVode's right-hand sides on the 0.1 s grid (the same on every grid within 3 %).
        let theirs = (h == 0.1).then(|| fmpy_rhs(dir.path(), &dq, 10.0, h, rtol, &[]));
        assert_target(&format!("Dahlquist rtol {rtol:e}, h {h}"), err, measured, rhs, theirs);
    }
    // rk45 within 3 rtol (as in the solver's own test, master/src/me).
    let rtol = 1e-8;
    let (r, _) = ok_run(dir.path(), "rk45", &(header(10.0, 0.1) + &unit("dq", &dq, &format!("kind = \"model-exchange\"\nsolver = \"rk45\"\nrtol = {rtol:e}\natol = 1e-14"))));
    for (t, x) in r.col("time").iter().zip(r.col("dq.x")) {
        let e = (-t).exp();
        assert!((x - e).abs() <= 3.0 * rtol * e, "rk45: x({t}) = {x}, exp(-t) = {e}");
    }
}

#[test]
fn stiff_van_der_pol_meets_its_tolerance_at_cvodes_cost() {
    // VanDerPol at mu = 1000, 0..1000 s, grid 10 s, rtol 1e-6 with the default solver
    // and atol (and the FMU's directional derivatives as Jacobian), over the first slow
    // branch and jump (at about (3/2 - ln 2) mu = 807 s), against fmpy's CVode at rtol
    // 1e-12 on the same FMU (CVODE, an independent implementation; the solver's own
    // test checks the same against a Dormand-Prince run on a plain Rust right-hand
    // side), scale 2 (x0's amplitude). The error shows most at t = 800 s, where the
    // slow branch ends. Measured 8.26 rtol with 1,166 right-hand sides; fmpy's CVode
    // at rtol 1e-6 (its atol = rtol) 166.5 rtol with 714; ours with atol = rtol was
    // 66.6 rtol (book/src/explanation/model-exchange-solver.md).
    let dir = tempfile::tempdir().unwrap();
    let vdp = reference_fmu("VanDerPol");
    let rtol = 1e-6;
    let s = header(1000.0, 10.0) + &unit("vdp", &vdp, &format!("kind = \"model-exchange\"\nrtol = {rtol:e}\n[unit.parameters]\nmu = 1000.0"));
    let (r, sum) = ok_run(dir.path(), "vdp", &s);
    let reference = fmpy_me(dir.path(), "VanDerPol", 1000.0, 10.0, 1e-12, &["mu=1000"]);
    let times = r.col("time");
    let (ours, fm) = (r.col("vdp.x0"), fmpy_at(&reference, "x0", &times));
    let err = ours.iter().zip(&fm).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / 2.0 / rtol;
    // The jump happened: x0 went from the right branch (x0 > 1) to the left (x0 < -1).
    assert!(ours.last().unwrap() < &-1.0, "{:?}", ours.last());
    let calls = &sum["instances"]["vdp"]["calls"];
    assert!(calls["fmi2GetDirectionalDerivative"].as_u64().unwrap() > 0, "{calls}");
    let cv = fmpy_rhs(dir.path(), &vdp, 1000.0, 10.0, rtol, &["mu=1000"]);
    assert_target("VanDerPol mu = 1000, rtol 1e-6, h 10", err, 8.26, our_rhs(&sum, "vdp"), Some(cv));
}

#[test]
fn stair_steps_at_its_time_events_and_stops_when_it_asks() {
    let dir = tempfile::tempdir().unwrap();
    let stair = reference_fmu("Stair");
    e2e_tests::me::stair_steps_at_whole_seconds(dir.path(), &stair, "fmi2");
}

#[test]
fn me_units_connect_to_cs_units_both_ways() {
    // CS Dahlquist -> ME Feedthrough (no states: outputs follow the inputs'
    // polynomial) and ME Dahlquist -> CS Feedthrough; with Feedthrough's
    // direct feedthrough its output equals its input at every point.
    let dir = tempfile::tempdir().unwrap();
    let (dq, ft) = (reference_fmu("Dahlquist"), reference_fmu("Feedthrough"));
    let s = header(2.0, 0.1).replace("extrapolation = 0", "extrapolation = 2")
        + &unit("cs_dq", &dq, "")
        + &unit("me_ft", &ft, "kind = \"model-exchange\"\nsolver = \"rk45\"")
        + &unit("me_dq", &dq, "kind = \"model-exchange\"\nsolver = \"rk45\"\nrtol = 1e-10\natol = 1e-12")
        + &unit("cs_ft", &ft, "")
        + "\n[[connection]]\nfrom = \"cs_dq.x\"\nto = \"me_ft.Float64_continuous_input\"\n"
        + "\n[[connection]]\nfrom = \"me_dq.x\"\nto = \"cs_ft.Float64_continuous_input\"\n";
    let (r, _) = ok_run(dir.path(), "mixed", &s);
    assert_eq!(r.col("me_ft.Float64_continuous_output"), r.col("cs_dq.x"));
    assert_eq!(r.col("cs_ft.Float64_continuous_output"), r.col("me_dq.x"));
    for (t, x) in r.col("time").iter().zip(r.col("me_dq.x")) {
        assert!((x - (-t).exp()).abs() < 1e-8, "me_dq.x({t}) = {x}");
    }
}

#[test]
fn bad_me_settings_are_exit_2_with_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let dq = reference_fmu("Dahlquist");
    for (extra, says) in [
        ("kind = \"model-exchange\"\nsolver = \"euler\"", "solver = \"euler\" is not \"bdf\" or \"rk45\""),
        ("kind = \"modelexchange\"", "kind = \"modelexchange\" is not"),
        ("kind = \"model-exchange\"\nrtol = 0.0", "rtol = 0 must be a number in (0, 1)"),
        ("solver = \"bdf\"", "solver, rtol and atol are settings of a model-exchange unit"),
    ] {
        let (code, _, _, log) = run(dir.path(), "bad", &(header(1.0, 0.1) + &unit("u", &dq, extra)));
        assert_eq!(code, 2, "{extra}: {log}");
        assert!(log.contains(says) && log.contains("bad.toml:"), "{extra}: {log}");
    }
}

/// The failing model-exchange FMU of `tests/data/bad_me`.
fn bad_me_fmu(dir: &Path) -> PathBuf {
    e2e_tests::c_fmu(dir, "bad_me")
}

#[test]
fn a_bad_me_fmu_fails_the_run_with_partial_results_naming_the_unit() {
    let dir = tempfile::tempdir().unwrap();
    let bad = bad_me_fmu(dir.path());
    for (mode, solver, says) in [
        (1, "rk45", "the derivative of state `x` (or the state itself) is not finite"),
        (1, "bdf", "the derivative of state `x` (or the state itself) is not finite"),
        (2, "bdf", "the event iteration did not converge: newDiscreteStatesNeeded still true after 100 calls of fmi2NewDiscreteStates at t = 0.5 s"),
    ] {
        let s = header(1.0, 0.1) + &unit("bad", &bad, &format!("solver = \"{solver}\"\n[unit.parameters]\nmode = {mode}"));
        let (code, results, sum, log) = run(dir.path(), &format!("bad{mode}{solver}"), &s);
        assert_eq!(code, 1, "mode {mode} {solver}: {log}");
        assert!(log.contains("bad") && log.contains(says), "mode {mode} {solver}: {log}");
        assert_eq!(sum["status"], "failed", "{sum}");
        // Partial results: the points before the failure, x = exp(-t) there.
        let r = results.expect("results.csv written");
        let (t, x) = (r.col("time"), r.col("bad.x"));
        assert!(t.len() >= 5 && *t.last().unwrap() <= 0.5 + 1e-9, "mode {mode}: {t:?}");
        for (t, x) in t.iter().zip(x) {
            assert!((x - (-t).exp()).abs() < 1e-4, "x({t}) = {x}");
        }
    }
}

/// A model-exchange force unit in an interface-Jacobian coupling: the stiff
/// two-mass oscillator of `master/tests/coupling.rs` (mass 1, 1 kg on k1 = 1
/// N/m, the CS unit `test_osc_mass1`; the link kc = 1e8 N/m, dc = 1e4 N s/m and
/// the heavy mass 2, M = k2 = 1e10, in the ME unit), both masses starting at
/// rest at x = A: the exact solution is the rigid mode x1 = x2 = A cos t. At
/// 100 times the explicit stability limit (h = 2e-2 s; the limit is
/// min(2 dc/kc, 2 m1/dc) = 2e-4 s by the Jury criterion, see coupling.rs) the
/// coupled run follows it well within 3 A h (the first-order bound of coupling.rs),
/// with the Jacobian from the ME FMU's fmi2GetDirectionalDerivative; the
/// same run without `[[coupling]]` blows up.
#[test]
fn a_model_exchange_force_unit_serves_the_interface_jacobian_coupling() {
    let dir = tempfile::tempdir().unwrap();
    // tests/data/osc_me: mass 2 of the oscillator as a model-exchange FMU with exact directional derivatives.
    let me = e2e_tests::c_fmu(dir.path(), "osc_me");
    let a = 0.01;
    let h = 2e-2;
    let scenario = |coupled: bool| {
        let mut s = format!("[simulation]\nstop_time = 2.0\n\n[algorithm]\nkind = \"jacobi\"\nextrapolation = 1\nstep = {h:?}\n");
        s += &unit("m1", &e2e_tests::fmu("test_osc_mass1"), &format!("[unit.parameters]\nk = 1.0\nx0 = {a:?}"));
        s += &unit("m2", &me, &format!("solver = \"rk45\"\nrtol = 1e-9\n[unit.parameters]\nm = 1e10\nk = 1e10\nkc = 1e8\ndc = 1e4\nx0 = {a:?}"));
        for (from, to) in [("m1.x1", "m2.x1"), ("m1.v1", "m2.v1"), ("m2.f_c", "m1.f_c")] {
            s += &format!("\n[[connection]]\nfrom = \"{from}\"\nto = \"{to}\"\n");
        }
        s += "\n[output]\nrecord = [\"m1.x1\", \"m2.x2\"]\n";
        if coupled {
            s += "\n[[coupling]]\nforce = \"m2\"\nmotion = \"m1\"\n";
        }
        s
    };
    let (r, sum) = ok_run(dir.path(), "coupled", &scenario(true));
    let (t, x1, x2) = (r.col("time"), r.col("m1.x1"), r.col("m2.x2"));
    let err = t.iter().zip(x1.iter().zip(&x2)).map(|(t, (x1, x2))| (x1 - a * t.cos()).abs().max((x2 - a * t.cos()).abs())).fold(0.0, f64::max);
    // Measured 4.0e-6 m, far inside the first-order bound 3 A h = 6e-4 m of coupling.rs.
    assert!(err < 1.2e-5, "coupled: error {err} against the rigid mode (measured 4.0e-6 m)");
    let dd = sum["instances"]["m2"]["calls"]["fmi2GetDirectionalDerivative"].as_u64().unwrap_or(0);
    eprintln!("coupled: max error {err:.3e} m (A = {a}), {dd} directional derivatives, {} steps", sum["macro_steps"]);
    assert!(dd >= 100, "{}", sum["instances"]["m2"]["calls"]);
    let (code, r, _, log) = run(dir.path(), "explicit", &scenario(false));
    let blew_up = code != 0 || r.is_some_and(|r| r.col("m1.x1").iter().any(|x| !x.is_finite() || x.abs() > 10.0 * a));
    assert!(blew_up, "the explicit run at 100 times its stability limit stayed bounded: {log}");
}

/// A model-exchange unit whose inputs come extrapolated from a co-simulation
/// unit: the symmetric two-mass oscillator (m1 = m2 = 1, k1 = k2 = kc = 1, mass
/// 1 from x1 = 1 at rest; `test_osc_mass1` as co-simulation, mass 2 as the
/// model-exchange `osc_me` with the default `bdf`), Jacobi with quadratic
/// extrapolation under error control at rtol 1e-6. Its inputs jump at every
/// communication point by the extrapolation error, which the error control
/// holds near the tolerance: the unit's solver goes on across those jumps
/// instead of restarting at order 1 at every point. Against the closed-form
/// normal modes x1 = (cos t + cos sqrt3 t) / 2, x2 = (cos t - cos sqrt3 t) / 2.
#[test]
fn a_model_exchange_unit_with_extrapolated_inputs_keeps_its_solver_across_their_small_jumps() {
    let dir = tempfile::tempdir().unwrap();
    let me = e2e_tests::c_fmu(dir.path(), "osc_me");
    let mut s = "[simulation]\nstop_time = 10.0\n\n[algorithm]\nkind = \"jacobi\"\nextrapolation = 2\nstep = 1e-3\nrtol = 1e-6\n".to_string();
    s += &unit("m1", &e2e_tests::fmu("test_osc_mass1"), "");
    s += &unit("m2", &me, "kind = \"model-exchange\"");
    for (from, to) in [("m1.x1", "m2.x1"), ("m1.v1", "m2.v1"), ("m2.f_c", "m1.f_c")] {
        s += &format!("\n[[connection]]\nfrom = \"{from}\"\nto = \"{to}\"\n");
    }
    s += "\n[output]\nrecord = [\"m1.x1\", \"m2.x2\"]\n";
    let (r, sum) = ok_run(dir.path(), "extrapolated", &s);
    let (t, x1, x2) = (r.col("time"), r.col("m1.x1"), r.col("m2.x2"));
    let sq3 = 3f64.sqrt();
    let err = t
        .iter()
        .zip(x1.iter().zip(&x2))
        .map(|(t, (x1, x2))| (x1 - 0.5 * (t.cos() + (sq3 * t).cos())).abs().max((x2 - 0.5 * (t.cos() - (sq3 * t).cos())).abs()))
        .fold(0.0, f64::max);
    let rhs = our_rhs(&sum, "m2");
    eprintln!("extrapolated inputs: error {err:.3e} (scale 1), {rhs} right-hand sides, {} macro steps ({} rejected)", sum["macro_steps"], sum["rejected_steps"]);
    // Measured: 2.02e-7 with 9,265 right-hand sides over 3,654 macro steps. With the
    // solver restarted at every communication point (before issue #35's change):
    // 3.81e-5, 30,239 right-hand sides, the same macro steps.
    assert!(err < 6e-7, "error {err:e} against the normal modes (measured 2.02e-7)");
    assert!(rhs < 15_000, "{rhs} right-hand sides (measured 9,265; 30,239 restarting at every point)");
}
