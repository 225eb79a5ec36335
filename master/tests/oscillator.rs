//! Two-mass oscillator split in two FMUs: convergence orders, error control,
//! Gauss-Seidel, threads. Reference: the closed-form normal-mode solution
//! (see `common::exact`) or a monolithic RK4 solution of the same linear ODE.

mod common;
use common::*;

fn fixed_error(order: u8, h: f64) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let alg = format!("kind = \"jacobi\"\nextrapolation = {order}\nstep = {h}");
    let sys = system(dir.path(), &oscillator(4.0, &alg, "", "", "interval = 0.2"));
    let (o, rec) = run(&sys, None);
    assert!(
        matches!(o.status, cosim::algorithm::Status::Completed),
        "{:?}",
        o.status
    );
    max_error(&rec, exact)
}

#[test]
fn fixed_step_global_error_falls_at_order_p_plus_1() {
    // Theory (Kübler & Schiehlen 2000; Arnold et al. 2013): with extrapolation of
    // order p and no algebraic loop the global error is O(h^(p+1)).
    let hs = [0.04, 0.02, 0.01, 0.005];
    for p in 0..=2u8 {
        let errs: Vec<f64> = hs.iter().map(|&h| fixed_error(p, h)).collect();
        let s = slope(&hs, &errs);
        eprintln!("extrapolation {p}: slope {s:.3}, errors {errs:?}");
        assert_converges_at_order(&hs, &errs, p as f64 + 1.0);
    }
}

fn controlled(rtol: f64) -> (f64, u64, u64) {
    let dir = tempfile::tempdir().unwrap();
    let alg = format!(
        "extrapolation = 1\nstep = 1e-3\nrtol = {rtol}\natol = {}",
        rtol * 1e-2
    );
    let sys = system(
        dir.path(),
        &oscillator(10.0, &alg, "", "", "interval = 0.1"),
    );
    let (o, rec) = run(&sys, None);
    assert!(
        matches!(o.status, cosim::algorithm::Status::Completed),
        "{:?}",
        o.status
    );
    (max_error(&rec, exact), o.macro_steps, o.rejected_steps)
}

#[test]
fn tightening_rtol_100x_lowers_the_error_at_least_10x() {
    let (e1, n1, _) = controlled(1e-3);
    let (e2, n2, _) = controlled(1e-5);
    eprintln!("rtol 1e-3 -> 1e-5: error {e1:e} -> {e2:e}, steps {n1} -> {n2}");
    assert!(e1 / e2 >= 10.0, "errors {e1:e} -> {e2:e}");
    // Estimate of order k = p + 1 = 2: steps grow like rtol^(-1/2), i.e. about 10x.
    let growth = n2 as f64 / n1 as f64;
    assert!((4.0..25.0).contains(&growth), "steps {n1} -> {n2}");
}

#[test]
fn error_control_beats_fixed_step_at_equal_step_count() {
    // A damped oscillator whose amplitude decays ~100x: the controller (atol
    // dominates late) lengthens its steps; a fixed step cannot.
    let dir = tempfile::tempdir().unwrap();
    let params = "d = 1.5";
    let alg = "extrapolation = 1\nstep = 1e-3\nrtol = 1e-4\natol = 1e-6\nmax_step = 0.5";
    let sys = system(
        dir.path(),
        &oscillator(40.0, alg, params, "", "interval = 0.25"),
    );
    let (o, rec) = run(&sys, None);
    let reference =
        |times: &[f64]| monolithic([1.0, 1.0, 1.5, 1.0, 1.0, 0.0, 1.0, 0.0], 1.0, times);
    let refs = reference(&rec.times);
    let err = |rec: &cosim::observer::Recorder, refs: &[(f64, f64)]| {
        rec.rows
            .iter()
            .zip(refs)
            .map(|(r, (a, b))| (r[0] - a).abs().max((r[1] - b).abs()))
            .fold(0.0, f64::max)
    };
    let e_ctrl = err(&rec, &refs);
    let n = o.macro_steps;
    let h_fixed = 40.0 / n as f64;
    let alg_fixed = format!("extrapolation = 1\nstep = {h_fixed}");
    let sys_f = system(
        dir.path(),
        &oscillator(40.0, &alg_fixed, params, "", "interval = 0.25"),
    );
    let (of, recf) = run(&sys_f, None);
    let e_fixed = err(&recf, &reference(&recf.times));
    eprintln!(
        "controlled {e_ctrl:e} ({n} steps) vs fixed {e_fixed:e} ({} steps)",
        of.macro_steps
    );
    assert!(
        of.macro_steps >= n,
        "fixed run took {} steps, controlled {n}",
        of.macro_steps
    );
    assert!(
        e_ctrl < e_fixed,
        "controlled {e_ctrl:e} ({n} steps) vs fixed {e_fixed:e} ({} steps)",
        of.macro_steps
    );
}

#[test]
fn gauss_seidel_converges_and_is_at_least_as_accurate_as_jacobi() {
    let dir = tempfile::tempdir().unwrap();
    let mut errs = Vec::new();
    for kind in ["jacobi", "gauss-seidel"] {
        let alg = format!("kind = \"{kind}\"\nextrapolation = 0\nstep = 0.01");
        let sys = system(dir.path(), &oscillator(4.0, &alg, "", "", "interval = 0.2"));
        let (_, rec) = run(&sys, None);
        errs.push(max_error(&rec, exact));
    }
    // Gauss-Seidel passes one of the two coupling directions exactly (interpolated).
    assert!(
        errs[1] <= errs[0],
        "jacobi {:e}, gauss-seidel {:e}",
        errs[0],
        errs[1]
    );
    assert!(errs[1] < 0.05, "gauss-seidel error {:e}", errs[1]);
}

#[test]
fn jacobi_on_threads_is_bit_identical_to_serial() {
    let dir = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for threads in [1, 2] {
        let alg = format!(
            "extrapolation = 2\nstep = 1e-3\nrtol = 1e-4\natol = 1e-7\nthreads = {threads}"
        );
        let sys = system(dir.path(), &oscillator(2.0, &alg, "", "", ""));
        let (_, rec) = run(&sys, None);
        runs.push(rec);
    }
    assert_eq!(runs[0].times.len(), runs[1].times.len());
    for (a, b) in runs[0].rows.iter().zip(&runs[1].rows) {
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

#[test]
fn units_that_cannot_interpolate_get_the_midpoint_value_second_order() {
    // A constant input equal to the extrapolation at t + h/2 is the midpoint rule:
    // local error O(h^3), global O(h^2) (one order above zero-order hold).
    let d = tempfile::tempdir().unwrap();
    let m1 = non_interpolating(d.path(), "test_osc_mass1");
    let m2 = non_interpolating(d.path(), "test_osc_mass2");
    let hs = [0.04, 0.02, 0.01, 0.005];
    let errs: Vec<f64> = hs
        .iter()
        .map(|&h| {
            let text = oscillator(
                4.0,
                &format!("extrapolation = 1\nstep = {h}"),
                "",
                "",
                "interval = 0.2",
            )
            .replace(&fmu("test_osc_mass1"), &m1)
            .replace(&fmu("test_osc_mass2"), &m2);
            let sys = system(d.path(), &text);
            assert!(!sys.units[0].can_interpolate);
            let (_, rec) = run(&sys, None);
            max_error(&rec, exact)
        })
        .collect();
    let s = slope(&hs, &errs);
    eprintln!("midpoint inputs: slope {s:.3}, errors {errs:?}");
    assert_converges_at_order(&hs, &errs, 2.0);
}

#[test]
fn a_unit_that_cannot_roll_back_forces_a_fixed_step_with_a_warning() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("m2");
    let file = std::fs::File::open(fmus().join("test_osc_mass2.fmu")).unwrap();
    zip::ZipArchive::new(file).unwrap().extract(&dir).unwrap();
    let p = dir.join("modelDescription.xml");
    let x = std::fs::read_to_string(&p).unwrap();
    std::fs::write(
        &p,
        x.replace(
            "canGetAndSetFMUstate=\"true\"",
            "canGetAndSetFMUstate=\"false\"",
        ),
    )
    .unwrap();
    let text = oscillator(1.0, "step = 0.01\nrtol = 1e-6", "", "", "")
        .replace(&fmu("test_osc_mass2"), &dir.display().to_string());
    let sys = system(d.path(), &text);
    assert!(
        sys.warnings
            .iter()
            .any(|w| w.contains("cannot save and restore")),
        "{:?}",
        sys.warnings
    );
    let (o, rec) = run(&sys, None);
    // Fixed step 0.01 over 1 s: 100 steps, none rejected, all of the same size.
    assert_eq!(o.macro_steps, 100);
    assert_eq!(o.rejected_steps, 0);
    assert!(rec.steps.iter().all(|&h| (h - 0.01).abs() < 1e-12));
}

#[test]
fn call_counts_snapshot_for_ten_fixed_jacobi_steps() {
    // Expected from the documented call order (algorithm module docs):
    // initialization propagates twice (in and after initialization mode), each
    // step propagates once; input derivatives start with the 2nd step (history of 2);
    // one SetReal per unit for the scenario's x0.
    // m2's only connected output (f_c) feeds through, so each propagation reads
    // it once, after setting its inputs (12 = 2 + 10), not before as well.
    let dir = tempfile::tempdir().unwrap();
    let sys = system(
        dir.path(),
        &oscillator(1.0, "extrapolation = 1\nstep = 0.1", "", "", ""),
    );
    let mut m =
        cosim::algorithm::Master::new(&sys, cosim::run::scenario_mode(&sys), false).unwrap();
    let o = m.run(&mut []);
    assert_eq!(o.macro_steps, 10);
    let stats = m.call_stats();
    let count = |u: usize, f: &str| stats[u].1.count(f).unwrap_or(0);
    let expect = [
        ("fmi2SetupExperiment", 1, 1),
        ("fmi2EnterInitializationMode", 1, 1),
        ("fmi2ExitInitializationMode", 1, 1),
        ("fmi2DoStep", 10, 10),
        ("fmi2GetReal", 12, 12),
        ("fmi2SetReal", 13, 13),
        ("fmi2SetRealInputDerivatives", 9, 9),
        ("fmi2GetFMUstate", 0, 0),
    ];
    for (f, a, b) in expect {
        assert_eq!((count(0, f), count(1, f)), (a, b), "{f}");
    }
}

#[test]
fn an_output_interval_does_not_cap_the_step_below_it() {
    // The controller's own step here is about 0.054 s on average (185 steps over
    // 10 s without an output grid, measured). With an output interval I = 0.05 s
    // the steps should reach I (200 grid intervals, some split where the error
    // needs it). Growing the step from the shortened one before a grid point (the
    // half step of "two equal steps instead of a sliver") instead of from the
    // controller's step kept them near I/2: 408 steps, largest 0.033 s, measured
    // before the fix; 251 steps, largest = I, after.
    let dir = tempfile::tempdir().unwrap();
    let alg = "extrapolation = 2\nstep = 1e-3\nrtol = 1e-2\natol = 1e-4";
    let sys = system(dir.path(), &oscillator(10.0, alg, "", "", "interval = 0.05"));
    let (o, rec) = run(&sys, None);
    assert!(matches!(o.status, cosim::algorithm::Status::Completed), "{:?}", o.status);
    let max = rec.steps.iter().cloned().fold(0.0, f64::max);
    eprintln!("{} steps, largest {max}", o.macro_steps);
    assert!(o.macro_steps < 300, "{} macro steps for 200 output intervals", o.macro_steps);
    assert!((max - 0.05).abs() < 1e-9, "largest step {max}, expected the output interval");
}

#[test]
fn limiting_signals_count_every_error_test() {
    // Every error test (accepted or rejected) has one connection with the largest
    // weighted defect: the counts add up to the tested steps (all of them, the
    // start-up steps included) and to the rejected steps.
    let dir = tempfile::tempdir().unwrap();
    let alg = "extrapolation = 1\nstep = 1e-3\nrtol = 1e-4\natol = 1e-6";
    let sys = system(dir.path(), &oscillator(5.0, alg, "", "", "interval = 0.1"));
    let (o, _) = run(&sys, None);
    assert!(matches!(o.status, cosim::algorithm::Status::Completed), "{:?}", o.status);
    let accepted: u64 = o.limiting.iter().map(|l| l.1).sum();
    let rejected: u64 = o.limiting.iter().map(|l| l.2).sum();
    assert_eq!(accepted, o.macro_steps, "{:?}", o.limiting);
    assert_eq!(rejected, o.rejected_steps, "{:?}", o.limiting);
    let names: Vec<&str> = o.limiting.iter().map(|l| l.0.as_str()).collect();
    for n in &names {
        assert!(
            ["m1.x1 -> m2.x1", "m1.v1 -> m2.v1", "m2.f_c -> m1.f_c"].contains(n),
            "unexpected signal name {n}"
        );
    }
    // Most frequent first.
    assert!(o.limiting.windows(2).all(|w| w[0].1 + w[0].2 >= w[1].1 + w[1].2));
}
