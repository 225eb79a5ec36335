//! Interface-Jacobian coupling (`cosim::coupling`) on the stiff
//! two-mass oscillator: mass 1 (1 kg, spring k1 = 1 N/m to ground) is tied to
//! mass 2 by the stiff spring-damper kc = 1e8 N/m, dc = 1e4 N s/m computed in
//! the force unit `test_osc_mass2`, which provides df_c/dx1 = -kc, df_c/dv1 = -dc.
//!
//! Mass 2 is heavy (M = 1e10 kg, k2 = 1e10 N/m): the method assumes a force unit
//! that is algebraic on the link's time scale (as the bearings are against the
//! engine block), see the limits in `cosim::coupling`. With k1/m1 = k2/M = 1 and
//! both masses starting at rest at x = A, the exact solution is the rigid mode
//! x1(t) = x2(t) = A cos t (the link is never stretched; the common frequency is
//! sqrt((k1 + k2)/(m1 + M)) = 1 rad/s).
//!
//! Explicit stability limit: with the force held over the step (zero-order
//! hold) and the far end of the link at rest, mass 1's step map has the
//! characteristic polynomial z^2 - (2 - a/2 - b) z + (1 + a/2 - b), a = kc h^2/m1,
//! b = dc h/m1 (k1 neglected), so by the Jury criterion h_e = min(2 dc/kc, 2 m1/dc)
//! = 2e-4 s. The test finds it numerically too: bisection on the spectral radius
//! of the exact step map of mass 1 (with k1) under the held force.

mod common;
use common::*;
use cosim::algorithm::Status;

const A: f64 = 0.01;
const KC: f64 = 1e8;
const DC: f64 = 1e4;

fn stiff(stop: f64, algorithm: &str, coupled: bool) -> String {
    let base = oscillator(
        stop,
        algorithm,
        "k = 1.0",
        &format!("m = 1e10\nk = 1e10\nkc = {KC:e}\ndc = {DC:e}"),
        "",
    )
    .replace("x0 = 0.0\n", &format!("x0 = {A}\n"))
    .replace("x0 = 1.0\n", &format!("x0 = {A}\n"));
    if coupled {
        format!("{base}\n[[coupling]]\nforce = \"m2\"\nmotion = \"m1\"\n")
    } else {
        base
    }
}

/// Spectral radius of mass 1's step map over `h` under the held force
/// f = -kc x0 - dc v0 (far end at rest), integrated exactly with k1 = 1, m1 = 1:
/// x(h) = (x0 - f) cos h + v0 sin h + f, v(h) = -(x0 - f) sin h + v0 cos h.
fn spectral_radius(h: f64) -> f64 {
    let map = |x0: f64, v0: f64| {
        let f = -KC * x0 - DC * v0;
        (
            (x0 - f) * h.cos() + v0 * h.sin() + f,
            -(x0 - f) * h.sin() + v0 * h.cos(),
        )
    };
    let (a, c) = map(1.0, 0.0);
    let (b, d) = map(0.0, 1.0);
    let (tr, det) = (a + d, a * d - b * c);
    let disc = tr * tr / 4.0 - det;
    if disc >= 0.0 {
        (tr / 2.0).abs() + disc.sqrt()
    } else {
        det.abs().sqrt()
    }
}

fn explicit_limit() -> f64 {
    let (mut lo, mut hi) = (1e-7, 1e-2);
    assert!(spectral_radius(lo) < 1.0 && spectral_radius(hi) > 1.0);
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if spectral_radius(mid) < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

fn rigid(t: f64) -> (f64, f64) {
    (A * t.cos(), A * t.cos())
}

#[test]
fn explicit_limit_found_numerically_matches_the_jury_criterion() {
    // Jury criterion (module docs): h_e = min(2 dc/kc, 2 m1/dc) = 2e-4 s.
    let h_e = explicit_limit();
    assert!((h_e / 2e-4 - 1.0).abs() < 1e-3, "{h_e}");
    // And the co-simulation itself: explicit at 0.8 h_e stays bounded and accurate,
    // at 1.25 h_e it grows.
    let dir = tempfile::tempdir().unwrap();
    let run_at = |h: f64| {
        let sys = system(
            dir.path(),
            &stiff(0.05, &format!("extrapolation = 0\nstep = {h:e}"), false),
        );
        run(&sys, None)
    };
    let (o, rec) = run_at(0.8 * h_e);
    assert!(matches!(o.status, Status::Completed), "{:?}", o.status);
    assert!(
        max_error(&rec, rigid) < 1e-3 * A,
        "{}",
        max_error(&rec, rigid)
    );
    let (_, rec) = run_at(1.25 * h_e);
    assert!(max_error(&rec, rigid) > A, "{}", max_error(&rec, rigid));
}

#[test]
fn coupled_run_is_stable_and_accurate_at_100_times_the_explicit_limit() {
    let h = 100.0 * explicit_limit();
    let dir = tempfile::tempdir().unwrap();
    let mut errs = Vec::new();
    for (p, hh) in [(0, h), (0, h / 2.0), (1, h)] {
        let sys = system(
            dir.path(),
            &stiff(2.0, &format!("extrapolation = {p}\nstep = {hh:e}"), true),
        );
        let (o, rec) = run(&sys, None);
        assert!(matches!(o.status, Status::Completed), "{:?}", o.status);
        assert_eq!(o.macro_steps, (2.0 / hh).round() as u64);
        let e = max_error(&rec, rigid);
        // With zero-order hold (p = 0) the frozen far end lags mass 1 by one step:
        // error about A * omega * h = 2e-2 A (first order, module docs of cosim::coupling);
        // p = 1 extrapolates the far end's motion through the force polynomial.
        assert!(e < 3.0 * A * h, "p = {p}, h = {hh}: error {e}");
        errs.push(e);
    }
    eprintln!(
        "max error / A at h = 100 h_e: p = 0 {:.2e}, p = 0 at h/2 {:.2e}, p = 1 {:.2e}",
        errs[0] / A,
        errs[1] / A,
        errs[2] / A
    );
    // Zero-order hold is first order: halving the step about halves the error.
    let ratio = errs[0] / errs[1];
    assert!((1.6..2.5).contains(&ratio), "{errs:?}");
    // Linear extrapolation of the force's residual rate is more accurate.
    assert!(errs[2] < 0.5 * errs[0], "{errs:?}");
}

#[test]
fn explicit_run_at_that_step_diverges() {
    let h = 100.0 * explicit_limit();
    let dir = tempfile::tempdir().unwrap();
    let sys = system(
        dir.path(),
        &stiff(2.0, &format!("extrapolation = 0\nstep = {h:e}"), false),
    );
    let (o, rec) = run(&sys, None);
    // Either the values overflow (the master stops at a non-finite output) or they
    // grow far beyond the amplitude A.
    let failed = matches!(o.status, Status::Failed(_));
    let e = max_error(&rec, rigid);
    assert!(failed || e > 1e6 * A, "{:?} {e}", o.status);
}

#[test]
fn with_error_control_the_coupled_run_takes_far_fewer_steps() {
    // Same tolerances for both: rtol 1e-3, absolute tolerances of 1% of the
    // amplitude: atol 1e-4 (m, m/s: A = 1e-2 m, A omega = 1e-2 m/s) and for the force
    // 1e4 N (= 0.1 mm of link deflection at kc = 1e8 N/m).
    let alg = "extrapolation = 1\nstep = 1e-5\nrtol = 1e-3\natol = 1e-4\nmax_step = 0.05\n[algorithm.atol_for]\n\"m2.f_c\" = 1e4";
    let dir = tempfile::tempdir().unwrap();
    let stop = 0.5;
    let (oe, rece) = run(&system(dir.path(), &stiff(stop, alg, false)), None);
    let (oc, recc) = run(&system(dir.path(), &stiff(stop, alg, true)), None);
    assert!(matches!(oe.status, Status::Completed), "{:?}", oe.status);
    assert!(matches!(oc.status, Status::Completed), "{:?}", oc.status);
    // The explicit run cannot exceed its stability limit (2e-4 s at zero-order hold,
    // less with linear extrapolation): at least stop / 2e-4 steps.
    assert!(oe.macro_steps as f64 >= stop / 2e-4, "{}", oe.macro_steps);
    assert!(
        oc.macro_steps * 10 < oe.macro_steps,
        "coupled {} (+{} rejected) vs explicit {} (+{} rejected)",
        oc.macro_steps,
        oc.rejected_steps,
        oe.macro_steps,
        oe.rejected_steps
    );
    eprintln!(
        "error control: coupled {} steps ({} rejected, error {:.2e}), explicit {} steps ({} rejected, error {:.2e})",
        oc.macro_steps,
        oc.rejected_steps,
        max_error(&recc, rigid),
        oe.macro_steps,
        oe.rejected_steps,
        max_error(&rece, rigid)
    );
    assert!(
        max_error(&recc, rigid) < 0.05 * A,
        "{}",
        max_error(&recc, rigid)
    );
}

#[test]
fn rollback_with_coupling_is_bit_identical() {
    // Rejected steps recompute the Jacobian from the restored state: a run with
    // rejections equals one that takes the accepted steps directly.
    let alg = "extrapolation = 1\nstep = 0.2\nrtol = 1e-3\n[algorithm.atol_for]\n\"m2.f_c\" = 1e4";
    let dir = tempfile::tempdir().unwrap();
    let sys = system(dir.path(), &stiff(0.5, alg, true));
    let (o, rec) = run(&sys, None);
    assert!(o.rejected_steps > 0, "the test needs rejections");
    let (o2, rec2) = run(
        &sys,
        Some(cosim::algorithm::StepMode::Prescribed { steps: rec.steps.clone(), jumps: rec.jumps.clone() }),
    );
    assert_eq!((o2.rejected_steps, o.macro_steps), (0, o2.macro_steps));
    for (a, b) in rec.rows.iter().zip(&rec2.rows) {
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
    }
}

#[test]
fn without_coupling_the_directional_derivatives_are_never_called() {
    // The same stiff scenario without [[coupling]] runs plain FMI: no
    // fmi2GetDirectionalDerivative, the linearisation inputs keep their start 0.
    let dir = tempfile::tempdir().unwrap();
    let sys = system(
        dir.path(),
        &stiff(0.01, "extrapolation = 1\nstep = 1e-4", false),
    );
    assert!(sys.couplings.is_empty());
    let mut m =
        cosim::algorithm::Master::new(&sys, cosim::run::scenario_mode(&sys), false).unwrap();
    let o = m.run(&mut []);
    assert_eq!(o.macro_steps, 100);
    let stats = m.call_stats();
    assert!(stats
        .iter()
        .all(|(_, s)| s.count("fmi2GetDirectionalDerivative").is_none()));
    // With the coupling: one call per known (x1, v1) and step on m2, one extra SetReal on m1.
    let sys = system(
        dir.path(),
        &stiff(0.01, "extrapolation = 1\nstep = 1e-4", true),
    );
    let mut m =
        cosim::algorithm::Master::new(&sys, cosim::run::scenario_mode(&sys), false).unwrap();
    let o = m.run(&mut []);
    let stats = m.call_stats();
    let count = |u: usize, f: &str| stats[u].1.count(f).unwrap_or(0);
    assert_eq!(count(1, "fmi2GetDirectionalDerivative"), 2 * o.macro_steps);
    assert_eq!(count(0, "fmi2GetDirectionalDerivative"), 0);
}

#[test]
fn bad_coupling_tables_exit_2_naming_file_and_line() {
    let d = tempfile::tempdir().unwrap();
    let base = stiff(0.01, "step = 1e-4", false);
    let table = |body: &str| format!("{base}\n[[coupling]]\n{body}\n");
    let cases = [
        (table("force = \"m2\"\nmotion = \"m3\""), "no unit `m3`"),
        (
            table("force = \"m1\"\nmotion = \"m2\""),
            "does not provide directional derivatives",
        ),
        (
            table("force = \"m2\"\nmotion = \"m1\"\nstiffness = 3"),
            "stiffness",
        ),
        (table("force = \"m2\"\nmotion = \"m2\""), "the same unit"),
        (
            table("force = \"m2\"\nmotion = \"m1\"\n[[coupling]]\nforce = \"m2\"\nmotion = \"m1\""),
            "declared twice",
        ),
        (
            table("force = \"m2\"\nmotion = \"m1\"")
                .replace("[[connection]]\nfrom = \"m2.f_c\"\nto = \"m1.f_c\"\n", ""),
            "connected both ways",
        ),
        (
            table("force = \"m2\"\nmotion = \"m1\"")
                .replace("k = 1.0\n", "k = 1.0\nf_c__d_x1 = 3.0\n"),
            "remove it from [unit.parameters]",
        ),
        (
            // A linearisation input fed by a connection (test_faulty's unitless y).
            table("force = \"m2\"\nmotion = \"m1\"").replace(
                "[[coupling]]",
                &format!("[[unit]]\nname = \"f\"\nfmu = \"{}\"\n\n[[connection]]\nfrom = \"f.y\"\nto = \"m1.f_c__d_x1\"\n\n[[coupling]]", fmu("test_faulty")),
            ),
            "is set by the coupling and must not be connected",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let path = d.path().join("s.toml");
        std::fs::write(&path, text).unwrap();
        let s = path.to_str().unwrap();
        let (code, _, err) = cli(&["check", s]);
        assert_eq!(code, 2, "case {i}: {err}");
        assert!(err.contains(needle), "case {i}: `{needle}` not in {err}");
        // File and line of the (first, or offending) [[coupling]] table.
        let first = text.lines().position(|l| l == "[[coupling]]").unwrap() + 1;
        let second = text
            .lines()
            .enumerate()
            .filter(|(_, l)| *l == "[[coupling]]")
            .nth(1)
            .map(|(k, _)| k + 1);
        let at = |l: usize| err.contains(&format!("s.toml:{l}"));
        assert!(
            at(first) || second.is_some_and(at) || (i == 2 && err.contains("s.toml:")),
            "case {i}: no file:line in {err}"
        );
    }
    // A valid table passes `cosim check`.
    let path = d.path().join("ok.toml");
    std::fs::write(&path, table("force = \"m2\"\nmotion = \"m1\"")).unwrap();
    let (code, _, err) = cli(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}
