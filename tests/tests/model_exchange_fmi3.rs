//! FMI 3.0 model-exchange FMUs as units: the Reference FMUs built for FMI 3.0
//! (BSD-2) run through their `<ModelExchange>` interface, integrated by the
//! master (`fmi3InstantiateModelExchange`, `fmi3UpdateDiscreteStates`, ...),
//! against closed forms, against fmpy's model-exchange runs (CVode), against
//! the Robertson problem's numbers in SUNDIALS' own example, and against the
//! FMI 2.0 builds of the same models (the same C model code: the two
//! versions' runs are the same numbers, bit for bit, since the adapter and its
//! solver are one code over both).
//!
//! The FMUs come from `COSIM_REFERENCE_FMUS3` (FMI 3.0) and
//! `COSIM_REFERENCE_FMUS` (FMI 2.0), built by `.ci/build-reference-fmus`;
//! without them these tests fail, saying so.

use e2e_tests::me::{analytic_bounces, bounces_seen, fmpy_at, fmpy_me, me_only, ok_run, run, unit};
use e2e_tests::reference::header;
use e2e_tests::Table;
use std::path::{Path, PathBuf};

fn fmi3(model: &str) -> PathBuf {
    e2e_tests::me::reference_fmu("COSIM_REFERENCE_FMUS3", model)
}

const ME: &str = "kind = \"model-exchange\"";

/// The columns `cols` of `a` and `b` are equal bit for bit, row by row.
fn same_bits(what: &str, a: &Table, b: &Table, cols: &[&str]) {
    assert_eq!(a.col("time").len(), b.col("time").len(), "{what}: rows");
    for c in cols {
        for (k, (x, y)) in a.col(c).iter().zip(b.col(c)).enumerate() {
            assert_eq!(x.to_bits(), y.to_bits(), "{what}: {c} in row {k} (t = {}): {x:e} against {y:e}", a.col("time")[k]);
        }
    }
}

/// The calls a run's unit `u` made.
fn calls<'a>(sum: &'a serde_json::Value, u: &str) -> &'a serde_json::Value {
    &sum["instances"][u]["calls"]
}

/// The same scenario with the FMI 2.0 build of each Reference FMU in it: the
/// same numbers bit for bit (measured: identical on every case here), and the
/// same number of right-hand sides under the version's name.
fn equals_fmi2(dir: &Path, name: &str, scenario: &str, r3: &Table, s3: &serde_json::Value, cols: &[&str], units: &[&str]) {
    let root3 = std::env::var("COSIM_REFERENCE_FMUS3").unwrap();
    let root2 = std::env::var("COSIM_REFERENCE_FMUS").unwrap();
    let (r2, s2) = ok_run(dir, &format!("{name}_fmi2"), &scenario.replace(&root3, &root2));
    same_bits(&format!("{name}: FMI 3.0 against FMI 2.0"), r3, &r2, cols);
    for u in units {
        assert_eq!(calls(s3, u)["fmi3GetContinuousStateDerivatives"], calls(&s2, u)["fmi2GetDerivatives"], "{name}: {u}");
    }
}

#[test]
fn dahlquist_follows_its_closed_form_and_equals_the_fmi2_build() {
    let dir = tempfile::tempdir().unwrap();
    let dq = fmi3("Dahlquist");
    // x' = -k x, x(0) = 1, k = 1: x = exp(-t) (closed form), 0..10 s, scale 1.
    // The default solver (bdf) at rtol 1e-6 and rk45 at rtol 1e-8; measured 0.71
    // rtol (bdf; the FMI 2.0 build's figure in model_exchange.rs too) and 0.074 rtol (rk45).
    for (solver, rtol, measured) in [("bdf", 1e-6, 0.71), ("rk45", 1e-8, 0.074)] {
        let s = header(10.0, 0.1) + &unit("dq", &dq, &format!("{ME}\nsolver = \"{solver}\"\nrtol = {rtol:e}\natol = {:e}", rtol * 1e-3));
        let (r, sum) = ok_run(dir.path(), &format!("dq_{solver}"), &s);
        let err = r.col("time").iter().zip(r.col("dq.x")).map(|(t, x)| (x - (-t).exp()).abs()).fold(0.0, f64::max) / rtol;
        eprintln!("Dahlquist FMI 3.0 {solver}: error {err:.3} rtol");
        assert!(err < 3.0 * measured, "{solver}: error {err} rtol against exp(-t) (measured {measured})");
        let c = calls(&sum, "dq");
        assert!(c["fmi3GetContinuousStateDerivatives"].as_u64().unwrap() > 50 && c["fmi3UpdateDiscreteStates"] == 1, "{c}");
        assert!(c.get("fmi3DoStep").is_none(), "run as model exchange: {c}");
        equals_fmi2(dir.path(), &format!("dq_{solver}"), &s, &r, &sum, &["dq.x"], &["dq"]);
    }
}

#[test]
fn van_der_pol_agrees_with_cvode_and_the_fmi2_build() {
    // VanDerPol (mu = 1, x0 = 2, x1 = 0), 0..20 s, grid 0.1 s, the default solver
    // at rtol 1e-8 with the FMU's directional derivatives as Jacobian, against
    // fmpy's CVode at rtol 1e-12 on the same FMU (an independent integrator),
    // scale 2 (x0's amplitude). Measured 42.8 rtol (8.6e-7 absolute; rk45 at the
    // same rtol 4.9 rtol: the bdf's accuracy, issue #35 item 1), within issue #35's
    // 1e-4 of the scale.
    let dir = tempfile::tempdir().unwrap();
    let vdp = fmi3("VanDerPol");
    let rtol = 1e-8;
    let s = header(20.0, 0.1) + &unit("vdp", &vdp, &format!("{ME}\nrtol = {rtol:e}"));
    let (r, sum) = ok_run(dir.path(), "vdp", &s);
    let reference = fmpy_me(dir.path(), &vdp, "vdp3", 20.0, 0.1, 1e-12, &[]);
    let times = r.col("time");
    let mut err: f64 = 0.0;
    for c in ["x0", "x1"] {
        let (ours, fm) = (r.col(&format!("vdp.{c}")), fmpy_at(&reference, c, &times));
        err = ours.iter().zip(&fm).map(|(a, b)| (a - b).abs()).fold(err, f64::max);
    }
    let err = err / 2.0 / rtol;
    eprintln!("VanDerPol FMI 3.0: error {err:.3} rtol against CVode");
    assert!(err < 130.0, "error {err} rtol of the scale against CVode at 1e-12 (measured 42.8)");
    assert!(calls(&sum, "vdp")["fmi3GetDirectionalDerivative"].as_u64().unwrap() > 0, "{}", calls(&sum, "vdp"));
    equals_fmi2(dir.path(), "vdp", &s, &r, &sum, &["vdp.x0", "vdp.x1"], &["vdp"]);
}

/// The stiff Robertson problem (`Roberts`, FMI 3.0 only: the upstream build
/// makes it for FMI 3.0 alone) from t = 1e-5 s (its default start, where fmpy
/// starts too) with the default solver at rtol 1e-6, against fmpy's CVode at
/// rtol 1e-10 (the mass fractions y1, y3 over their sum 1, y2 over its peak
/// 3.65e-5), and against SUNDIALS' example `cvRoberts_dns` (CVODE at rtol
/// 1e-4, its printed 7 digits): y = (9.851712e-01, 3.386380e-05,
/// 1.479493e-02) at t = 0.4 s, (4.938328e-03, 1.985006e-08, 9.950617e-01) at
/// t = 4e5 s; its roots y3 = 0.01 at t = 0.26402 s and y1 = 1e-4 at
/// t = 2.0795e7 s (fmpy's CVode run from 1e-5 s at rtol 1e-10: 0.2640291 s and
/// 2.079550e7 s). (The upstream `Roberts_out.csv` is no reference: it holds
/// BouncingBall's columns `time,h,v`.)
#[test]
fn roberts_agrees_with_cvode_and_sundials_and_finds_its_roots() {
    let dir = tempfile::tempdir().unwrap();
    let rob = fmi3("Roberts");
    let rtol = 1e-6;
    let scenario = |stop: f64, h: f64, rtol: f64| format!("[simulation]\nstart_time = 1e-5\nstop_time = {stop:?}\n\n[algorithm]\nkind = \"jacobi\"\nextrapolation = 0\nstep = {h:?}\n") + &unit("r", &rob, &format!("{ME}\nrtol = {rtol:e}"));
    // Measured (error over the scale, in rtol, worst component): 20.1 (y2; y1 and
    // y3 4.3) on the short grid, 0.38 on the long one; against cvRoberts_dns at
    // most 1.9e-5 of the scale (y2 at 0.4 s), within its rtol 1e-4.
    for (stop, h, at, sundials, measured) in [
        (4.0 + 1e-5, 0.04, 0.4 + 1e-5, [9.851712e-01, 3.386380e-05, 1.479493e-02], 20.1),
        (4e5 + 1e-5, 4e3, 4e5 + 1e-5, [4.938328e-03, 1.985006e-08, 9.950617e-01], 0.38),
    ] {
        let (r, sum) = ok_run(dir.path(), &format!("rob{stop}"), &scenario(stop, h, rtol));
        let reference = fmpy_me(dir.path(), &rob, &format!("rob{stop}"), stop, h, 1e-10, &[]);
        let times = r.col("time");
        let mut worst: f64 = 0.0;
        // The scale of the mass fractions y1 and y3 is their sum, 1; y2's its peak.
        let y2_peak = fmpy_at(&reference, "y2", &times).iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let scales = [1.0, y2_peak.max(3.65e-5), 1.0];
        for (c, scale) in ["y1", "y2", "y3"].into_iter().zip(scales) {
            let (ours, fm) = (r.col(&format!("r.{c}")), fmpy_at(&reference, c, &times));
            let e = ours.iter().zip(&fm).map(|(a, b)| (a - b).abs() / scale / rtol).fold(0.0, f64::max);
            eprintln!("Roberts to {stop} s: {c} {e:.3} rtol of its scale {scale:e}");
            worst = worst.max(e);
        }
        eprintln!("Roberts to {stop} s: error {worst:.3} rtol of the scale against CVode");
        assert!(worst < 3.0 * measured, "to {stop} s: error {worst} rtol of the scale against CVode at 1e-10 (measured {measured})");
        // SUNDIALS' numbers (CVODE at rtol 1e-4, so within 1e-4 of the scale).
        let k = times.iter().position(|t| (t - at).abs() < 1e-9 * at).unwrap();
        for ((c, want), scale) in ["y1", "y2", "y3"].iter().zip(sundials).zip(scales) {
            let got = r.col(&format!("r.{c}"))[k];
            let dev = (got - want).abs() / scale;
            eprintln!("Roberts at {at} s: {c} {got:e}, cvRoberts_dns {want:e}: {dev:.2e} of the scale");
            assert!(dev < 1e-4, "{c} at t = {at}: {got}, cvRoberts_dns {want}");
        }
        assert!(calls(&sum, "r")["fmi3GetDirectionalDerivative"].as_u64().unwrap() > 0, "{}", calls(&sum, "r"));
    }
    // The roots, at rtol 1e-9 (at 1e-6 the 4 rtol of y3 above put the first
    // 1.2 ms late: y3 grows at 3.5e-3 / s there): an event (fmi3EnterEventMode)
    // is counted when the run ends after it and not when it ends before (the
    // solver never steps past the stop time the FMU was told). The brackets are
    // 1e-5 s and 2e4 s around CVode's roots.
    for (stop, h, events) in [(0.26402, 0.01, 0), (0.26404, 0.01, 1), (2.0794e7, 1e5, 1), (2.0796e7, 1e5, 2)] {
        let (_, sum) = ok_run(dir.path(), &format!("root{stop}"), &scenario(stop, h, 1e-9));
        assert_eq!(calls(&sum, "r")["fmi3EnterEventMode"].as_u64().unwrap_or(0), events, "stop {stop} s: {}", calls(&sum, "r"));
    }
}

#[test]
fn bouncing_ball_bounces_at_the_closed_form_times_with_and_without_rollback() {
    let dir = tempfile::tempdir().unwrap();
    let ball = fmi3("BouncingBall");
    let exact = analytic_bounces();
    let s = header(3.0, 0.01) + &unit("ball", &ball, &format!("{ME}\nsolver = \"rk45\"\nrtol = 1e-10\natol = 1e-12"));
    let (r, sum) = ok_run(dir.path(), "ball", &s);
    let seen = bounces_seen(&r, "ball");
    // 10 flights (the 11th bounce leaves slower than v_min); measured within
    // 2.6e-11 s of the closed form, as the FMI 2.0 build.
    assert_eq!(seen.len(), 10, "{seen:?}");
    for (k, (a, b)) in seen.iter().zip(&exact).enumerate() {
        assert!((a - b).abs() < 8e-11, "bounce {}: at {a} s, closed form {b} s", k + 1);
    }
    assert_eq!(calls(&sum, "ball")["fmi3EnterEventMode"], serde_json::json!(11), "{}", calls(&sum, "ball"));
    equals_fmi2(dir.path(), "ball", &s, &r, &sum, &["ball.h", "ball.v"], &["ball"]);
    // With error control the master locates the jumps of v (connected to a CS
    // Feedthrough) by rejected steps and rollbacks of the ME unit
    // (fmi3SetFMUState plus the wrapper's own state); the bounce times stay,
    // and the ball's run is the FMI 2.0 build's, bit for bit.
    let ctl = "[simulation]\nstop_time = 3.0\n\n[algorithm]\nkind = \"jacobi\"\nextrapolation = 1\nstep = 0.01\nrtol = 1e-4\natol = 1e-6\nmin_step = 1e-6\njump_resolution = 1e-4\n";
    let s = format!("{ctl}{}{}\n[[connection]]\nfrom = \"ball.v\"\nto = \"ft.Float64_continuous_input\"\n", unit("ball", &ball, "solver = \"rk45\"\nrtol = 1e-10\natol = 1e-12\nkind = \"model-exchange\""), unit("ft", &fmi3("Feedthrough"), ""));
    let (r, sum) = ok_run(dir.path(), "ball_ctl", &s);
    assert!(sum["rejected_steps"].as_u64().unwrap() > 0, "{sum}");
    assert!(calls(&sum, "ball")["fmi3SetFMUState"].as_u64().unwrap() > 0, "{}", calls(&sum, "ball"));
    let seen = bounces_seen(&r, "ball");
    // Measured: the same 10 bounces, within 2.8e-11 s of the closed form.
    assert_eq!(seen.len(), 10, "{seen:?}");
    for (a, b) in seen.iter().zip(&exact) {
        assert!((a - b).abs() < 9e-11, "with rollbacks: bounce at {a} s, closed form {b} s");
    }
    equals_fmi2(dir.path(), "ball_ctl", &s, &r, &sum, &["ball.h", "ball.v"], &["ball"]);
}

#[test]
fn stair_steps_at_its_time_events_and_stops_when_it_asks() {
    let dir = tempfile::tempdir().unwrap();
    let stair = fmi3("Stair");
    e2e_tests::me::stair_steps_at_whole_seconds(dir.path(), &stair, "fmi3");
}

#[test]
fn an_fmi3_fmu_runs_as_model_exchange_when_it_has_only_that_or_the_scenario_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let dq = fmi3("Dahlquist");
    let only = me_only(&dq, "Dahlquist3", dir.path());
    // Both interfaces, no `kind`: co-simulation (fmi3DoStep).
    let (_, sum) = ok_run(dir.path(), "both", &(header(1.0, 0.1) + &unit("u", &dq, "")));
    assert!(calls(&sum, "u")["fmi3DoStep"].as_u64().unwrap() > 0, "{}", calls(&sum, "u"));
    // Model exchange only, no `kind`: model exchange, x = exp(-t) to the default rtol 1e-6.
    let (r, sum) = ok_run(dir.path(), "only", &(header(1.0, 0.1) + &unit("u", &only, "")));
    assert!(calls(&sum, "u")["fmi3GetContinuousStateDerivatives"].as_u64().unwrap() > 0 && calls(&sum, "u").get("fmi3DoStep").is_none(), "{}", calls(&sum, "u"));
    for (t, x) in r.col("time").iter().zip(r.col("u.x")) {
        assert!((x - (-t).exp()).abs() < 3e-6, "x({t}) = {x}");
    }
    // `kind = "co-simulation"` of a model-exchange-only FMU: a scenario error naming the line.
    let (code, _, _, log) = run(dir.path(), "bad", &(header(1.0, 0.1) + &unit("u", &only, "kind = \"co-simulation\"")));
    assert_eq!(code, 2, "{log}");
    assert!(log.contains("bad.toml:") && log.contains("has model exchange only"), "{log}");
    // `cosim inspect` names the interface.
    let o = std::process::Command::new(e2e_tests::cosim_bin()).arg("inspect").arg(&dq).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("FMI 3.0 model exchange (kind = \"model-exchange\"): modelIdentifier=Dahlquist states=x eventIndicators=0"), "{text}");
}

#[test]
fn isolated_fmi3_model_exchange_units_equal_in_process_ones_bit_for_bit() {
    // BouncingBall with the default solver and VanDerPol (mu = 1) with its
    // Jacobian, in a host process each (`isolate = true`) and in this one.
    let dir = tempfile::tempdir().unwrap();
    let scenario = |isolate: bool| {
        let extra = format!("{ME}\nisolate = {isolate}");
        header(5.0, 0.05) + &unit("ball", &fmi3("BouncingBall"), &extra) + &unit("vdp", &fmi3("VanDerPol"), &format!("{extra}\nrtol = 1e-8"))
    };
    let (a, _) = ok_run(dir.path(), "local", &scenario(false));
    let (b, sum) = ok_run(dir.path(), "isolated", &scenario(true));
    same_bits("isolated against in-process", &a, &b, &["ball.h", "ball.v", "vdp.x0", "vdp.x1"]);
    // Counted as the in-process unit's calls are, a step as one modelExchangeStep.
    assert_eq!(calls(&sum, "ball")["modelExchangeStep"], serde_json::json!(100), "{}", calls(&sum, "ball"));
    assert!(calls(&sum, "ball")["fmi3GetFloat64"].as_u64().unwrap() > 0, "{}", calls(&sum, "ball"));
}
