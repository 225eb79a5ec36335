//! `Execution::step` driven directly, one macro step at a time: what each call
//! reports (accepted, rejected and why, stopped, failed), that a rejection
//! leaves the run where it was, that the end repeats, and that
//! `Execution::finish` counts what the steps reported.

mod common;
use common::*;
use cosim::algorithm::{Execution, Failure, Master, Rejection, Status, StepOutcome, Stopped};

fn master_for(sys: &cosim::system::System) -> Master<'_> {
    Master::new(sys, cosim::run::scenario_mode(sys), false).unwrap_or_else(|e| panic!("{e}"))
}

/// Fixed step 0.1 to 1.0: exactly ten accepted steps at t = 0.1 k (the grid
/// is k h, not a running sum: the last lands on 1.0), then `Stopped(StopTime)`
/// on every further call, and the outcome counts ten steps, none rejected.
#[test]
fn fixed_steps_are_accepted_on_the_grid_then_the_stop_repeats() {
    let dir = tempfile::tempdir().unwrap();
    let sys = system(dir.path(), &oscillator(1.0, "extrapolation = 1\nstep = 0.1", "", "", ""));
    let mut m = master_for(&sys);
    let mut exec = Execution::start(&mut m, &mut []);
    for k in 1..=10 {
        match exec.step(&mut []) {
            StepOutcome::Accepted { time, step, error } => {
                assert!((time - 0.1 * k as f64).abs() < 1e-12, "step {k} ends at {time}");
                assert!((step - 0.1).abs() < 1e-12, "step {k} is {step}");
                assert!(error.is_none(), "no tolerance set, yet an error estimate {error:?}");
            }
            other => panic!("step {k}: {other:?}"),
        }
    }
    for _ in 0..2 {
        assert!(matches!(exec.step(&mut []), StepOutcome::Stopped(Stopped::StopTime)));
    }
    let o = exec.finish(Status::Completed, &mut []);
    assert_eq!((o.macro_steps, o.rejected_steps), (10, 0));
    assert!((o.end_time - 1.0).abs() < 1e-12);
}

/// Error control at rtol 1e-8 from a far too large initial step (0.25 s for
/// an oscillator of period 2 pi / sqrt 3 = 3.6 s). First-order extrapolation
/// starts at order 0 (one point) and its first step is tested at that order:
/// the initial step is rejected (error estimate 5.7e7, which the former
/// untested start accepted) and retried smaller; rejections by the error test
/// (error above 1, a smaller retry) each leave the run where it was; accepted
/// steps advance time by their step with an error <= 1, but for the start's
/// order-0 step, forced at `min_step`, whose warning names the connection
/// that limited it with its defect (v1's, from the closed form); the outcome's
/// counters equal the reported accepts, rejects and forced steps.
#[test]
fn a_rejected_step_stays_put_and_the_counts_match_the_outcome() {
    let dir = tempfile::tempdir().unwrap();
    let alg = "extrapolation = 1\nstep = 0.25\nmin_step = 1e-9\nmax_step = 0.5\nrtol = 1e-8\natol = 1e-10";
    let sys = system(dir.path(), &oscillator(0.5, alg, "", "", ""));
    let mut m = master_for(&sys);
    let mut exec = Execution::start(&mut m, &mut []);
    match exec.step(&mut []) {
        StepOutcome::Rejected { time, step, why: Rejection::ErrorTest { error, next } } => {
            assert!(time == 0.0 && step == 0.25 && error > 1e6 && next < step, "start-up step: {time} {step} {error} {next}")
        }
        other => panic!("start-up step: {other:?}"),
    }
    let (mut accepted, mut rejected, mut forced, mut t_last) = (0u64, 1u64, 0u64, 0.0);
    loop {
        match exec.step(&mut []) {
            StepOutcome::Rejected { time, step, why } => {
                assert_eq!(time, t_last, "a rejection moved the run");
                match why {
                    Rejection::ErrorTest { error, next } => assert!(error > 1.0 && next < step, "error {error}, next {next} after {step}"),
                    other => panic!("unexpected rejection {other:?}"),
                }
                rejected += 1;
            }
            StepOutcome::Accepted { time, step, error } => {
                assert!(time > t_last && (time - t_last - step).abs() < 1e-15, "from {t_last} by {step} to {time}");
                // At the start (order 0, one point) the defect of v1, which starts at 0,
                // is h |v1'| against atol = 1e-10: below min_step = 1e-9 (measured: one
                // step forced at min_step with error 11.5, then order 1 and errors <= 1).
                let e = error.expect("a controlled step has an error estimate");
                if e > 1.0 {
                    assert_eq!(step, 1e-9, "accepted at {time} with error {e} above min_step");
                    forced += 1;
                }
                t_last = time;
                accepted += 1;
            }
            StepOutcome::Stopped(s) => {
                assert_eq!(s, Stopped::StopTime);
                break;
            }
            StepOutcome::Failed(f) => panic!("{f:?}"),
        }
        assert!(accepted + rejected < 100_000, "no end in sight");
    }
    assert!(rejected >= 1, "no step was rejected at rtol 1e-8");
    assert!((t_last - 0.5).abs() < 1e-12, "ended at {t_last}");
    let o = exec.finish(Status::Completed, &mut []);
    assert_eq!((o.macro_steps, o.rejected_steps, o.forced_steps), (accepted, rejected, forced));
    assert!(forced <= 1, "{forced} forced steps");
    // The forced step names the connection that limited it: v1, whose
    // order-0 prediction (held at 0) misses v1(h) = x1''(0) h = -2 h (from
    // `exact`: x1 = (cos t + cos sqrt(3) t) / 2, so x1''(0) = -2) at h =
    // min_step = 1e-9, i.e. a defect of -2e-9 and 20 times atol = 1e-10.
    assert!(forced == 1 && o.warnings.len() == 1, "{forced} forced steps, warnings {:?}", o.warnings);
    {
        let w = &o.warnings[0];
        let largest = w.split("largest: ").nth(1).unwrap_or_else(|| panic!("no largest connection: {w}"));
        assert!(largest.starts_with("m1.v1 -> m2.v1 (defect "), "{w}");
        let defect: f64 = largest["m1.v1 -> m2.v1 (defect ".len()..].split(',').next().unwrap().parse().unwrap();
        assert!((defect / -2e-9 - 1.0).abs() < 1e-6, "defect {defect}, expected -2e-9: {w}");
        assert!(largest.ends_with("weighted 20.000)"), "{w}");
    }
}

/// A unit that returns fmi2Error at t = 0.05: the steps before are accepted,
/// then `Failed` with the unit's call error, and that is what every further call returns.
#[test]
fn a_failing_unit_ends_the_steps_with_the_same_failure_each_call() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "[simulation]\nstop_time = 0.1\n\n[algorithm]\nstep = 0.01\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\nerror_time = 0.05\n",
        fmu("test_faulty")
    );
    let sys = system(dir.path(), &text);
    let mut m = master_for(&sys);
    let mut exec = Execution::start(&mut m, &mut []);
    let mut accepted = 0;
    let failure = loop {
        match exec.step(&mut []) {
            StepOutcome::Accepted { .. } => accepted += 1,
            StepOutcome::Failed(f) => break f,
            other => panic!("{other:?}"),
        }
        assert!(accepted < 20, "never failed");
    };
    assert!((4..=6).contains(&accepted), "{accepted} steps before the failure at 0.05 with h = 0.01");
    assert!(matches!(failure, Failure::Call(_)) && failure.to_string().contains("deliberate failure"), "{failure}");
    match exec.step(&mut []) {
        StepOutcome::Failed(again) => assert_eq!(format!("{again:?}"), format!("{failure:?}")),
        other => panic!("after the failure: {other:?}"),
    }
    let o = exec.finish(Status::Failed(failure), &mut []);
    assert_eq!(o.macro_steps, accepted);
}

/// A recorded input shows the value set at that communication point, whether
/// or not its unit feeds through: with Jacobi and held inputs (order 0), m1's
/// `f_c` (m1 has no feedthrough, so it is not otherwise read after its inputs
/// are set) equals its source `m2.f_c` at every recorded time, and m2's `x1`
/// (m2 feeds through) equals `m1.x1`.
#[test]
fn a_recorded_input_shows_the_value_set_at_that_point() {
    let dir = tempfile::tempdir().unwrap();
    let text = oscillator(1.0, "kind = \"jacobi\"\nextrapolation = 0\nstep = 0.1", "", "", "")
        .replace(r#"record = ["m1.x1", "m2.x2"]"#, r#"record = ["m1.f_c", "m2.f_c", "m2.x1", "m1.x1"]"#);
    let sys = system(dir.path(), &text);
    assert!(!sys.units[0].has_feedthrough() && sys.units[1].has_feedthrough());
    let (o, rec) = run(&sys, None);
    assert!(matches!(o.status, Status::Completed), "{:?}", o.status);
    assert_eq!(rec.rows.len(), 11);
    for (t, r) in rec.times.iter().zip(&rec.rows) {
        assert_eq!(r[0].to_bits(), r[1].to_bits(), "t = {t}: m1.f_c = {} but m2.f_c = {}", r[0], r[1]);
        assert_eq!(r[2].to_bits(), r[3].to_bits(), "t = {t}: m2.x1 = {} but m1.x1 = {}", r[2], r[3]);
    }
    assert_ne!(rec.rows[1][0], rec.rows[5][0], "the coupling force changes over the run");
}

/// What the run (`run.rs`) reads from the master around the steps, through
/// its accessors: `initialized()` is false until the first step initializes
/// the units and true after; `outputs()` holds every unit's values at the
/// last accepted point (m1.x1 and m2.x2 of the oscillator after 0.6 s at a
/// 0.01 s step against the closed form `exact`: measured 1.8e-5 and 1.2e-5
/// off, bounds 5e-5 and 4e-5); `exact()` has one store per unit (both empty:
/// the units have Real outputs only); `recent_logs()` gives each unit's messages since last asked
/// (`test_faulty` logs a warning in every step ending after `warn_time` =
/// 0.25 s: of three 0.1 s steps, the one ending at 0.3 s), then nothing; `terminate_all()` calls
/// `fmi2Terminate` once on every unit.
#[test]
fn the_masters_accessors_show_values_logs_and_termination() {
    let dir = tempfile::tempdir().unwrap();
    let sys = system(dir.path(), &oscillator(0.6, "extrapolation = 1\nstep = 0.01", "", "", ""));
    let mut m = master_for(&sys);
    assert!(!m.initialized(), "initialized before the first step");
    let mut exec = Execution::start(&mut m, &mut []);
    while let StepOutcome::Accepted { .. } = exec.step(&mut []) {}
    drop(exec);
    assert!(m.initialized());
    let col = |u: usize, name: &str| sys.units[u].output_names.iter().position(|n| n == name).unwrap_or_else(|| panic!("no output {name}"));
    let (x1, x2) = exact(0.6);
    let (o1, o2) = (m.outputs()[0][col(0, "x1")], m.outputs()[1][col(1, "x2")]);
    assert_eq!(m.outputs().len(), 2);
    assert!((o1 - x1).abs() < 5e-5 && (o2 - x2).abs() < 4e-5, "x1 {o1} (exact {x1}), x2 {o2} (exact {x2})");
    assert!(m.exact().len() == 2 && m.exact().iter().all(|e| e.strings.is_empty() && e.int64.is_empty() && e.uint64.is_empty() && e.binary.is_empty()), "exact values of Real-only units");
    m.terminate_all();
    for (name, stats) in m.call_stats() {
        assert_eq!(stats.count("fmi2Terminate"), Some(1), "{name} not terminated once");
    }

    let text = format!(
        "[simulation]\nstop_time = 0.4\n\n[algorithm]\nstep = 0.1\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\nwarn_time = 0.25\n",
        fmu("test_faulty")
    );
    let sys = system(dir.path(), &text);
    let mut m = master_for(&sys);
    let mut exec = Execution::start(&mut m, &mut []);
    for _ in 0..3 {
        assert!(matches!(exec.step(&mut []), StepOutcome::Accepted { .. }));
    }
    drop(exec);
    let logs = m.recent_logs();
    assert_eq!(logs.len(), 1);
    assert_eq!(logs[0].0, "f");
    assert_eq!(logs[0].1, vec!["[Warning] warn_time = 0.25 s passed at t = 0.30000000000000004 s".to_string()], "{logs:?}");
    assert_eq!(m.recent_logs(), vec![("f".to_string(), Vec::new())], "messages given twice");
}

/// Step `exec` to its end, every step accepted with an error estimate of
/// exactly 0; the largest step taken.
fn largest_step_all_at_error_zero(exec: &mut Execution) -> f64 {
    let mut largest: f64 = 0.0;
    loop {
        match exec.step(&mut []) {
            StepOutcome::Accepted { step, error, time } => {
                assert_eq!(error, Some(0.0), "the error estimate of the step to {time}");
                largest = largest.max(step);
            }
            StepOutcome::Stopped(_) => return largest,
            other => panic!("{other:?}"),
        }
    }
}

/// The error estimate where there is nothing to estimate: `test_faulty` `f`
/// with `z = gain u + offset` = 1 for all time (gain 0, offset 1) feeds `g.u`,
/// so the one coupling signal is constant and every step's defect is exactly
/// 0 (a constant is extrapolated exactly at every order). Every step is
/// accepted with error 0 (the RMS of one zero; never NaN), the step grows to
/// `max_step`, and no connection is named as limiting a step (the largest
/// weighted defect is 0, which limits nothing). `g.y` is the integral of 1 + 1.
#[test]
fn a_constant_coupling_signal_limits_no_step() {
    let dir = tempfile::tempdir().unwrap();
    let f = fmu("test_faulty");
    let text = format!(
        "[simulation]\nstop_time = 1.0\n\n[algorithm]\nstep = 0.01\nmax_step = 0.25\nrtol = 1e-6\n\n[[unit]]\nname = \"f\"\nfmu = \"{f}\"\n[unit.parameters]\noffset = 1.0\n\n[[unit]]\nname = \"g\"\nfmu = \"{f}\"\n\n[[connection]]\nfrom = \"f.z\"\nto = \"g.u\"\n"
    );
    let sys = system(dir.path(), &text);
    let mut m = master_for(&sys);
    let mut exec = Execution::start(&mut m, &mut []);
    assert_eq!(largest_step_all_at_error_zero(&mut exec), 0.25, "the step did not grow to max_step");
    let o = exec.finish(Status::Completed, &mut []);
    assert!(o.limiting.iter().all(|(_, acc, rej)| *acc == 0 && *rej == 0), "a constant signal limited steps: {:?}", o.limiting);
    let y = m.outputs()[1][sys.units[1].output_names.iter().position(|n| n == "y").unwrap()];
    assert!((y - 2.0).abs() < 1e-12, "g.y = {y}, the integral of 1 + 1 over 1 s is 2");
}

/// Error control on a unit with no coupling signal at all: nothing to
/// estimate, so every step is accepted with error 0 (not the NaN of an RMS
/// over no signals) and grows to `max_step`; `f.y` is the integral of 1.
#[test]
fn error_control_without_coupling_signals_accepts_every_step_with_error_zero() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "[simulation]\nstop_time = 1.0\n\n[algorithm]\nstep = 0.01\nmax_step = 0.25\nrtol = 1e-6\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n",
        fmu("test_faulty")
    );
    let sys = system(dir.path(), &text);
    let mut m = master_for(&sys);
    let mut exec = Execution::start(&mut m, &mut []);
    assert_eq!(largest_step_all_at_error_zero(&mut exec), 0.25, "the step did not grow to max_step");
    drop(exec);
    let y = m.outputs()[0][sys.units[0].output_names.iter().position(|n| n == "y").unwrap()];
    assert!((y - 1.0).abs() < 1e-12, "f.y = {y}");
}

/// The warning of a run whose adaptive settling never settles names the
/// energy criterion only when the energy criterion failed. `test_faulty` `f`
/// with no input has `y = t` (the integral of 1) and `z = offset` = 1 for all
/// time. The cycle variable `y` grows by 4 pi a cycle, so two cycles of the
/// settle signal `y` never agree and settling ends after `max_settle_cycles`
/// = 3, not converged. The energy criterion takes the kinetic energy and the
/// cumulative work at the cycle ends: with `[z, y]` the kinetic energy does
/// not change (0 of the cycle's work 4 pi, by hand: 0 / 4 pi = 0, within the
/// tolerance 0.1), so the warning says nothing of energy; with `[y, y]` it
/// changes by exactly the cycle's work (ratio 1, by hand), beyond 0.1, and
/// the warning says so with both figures.
#[test]
fn the_not_settled_warning_names_the_energy_only_when_it_changed_beyond_its_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = |energy: &str| {
        format!(
            "[simulation]\ncycles = 1\nsettle_cycles = 1\ncycle_variable = \"f.y\"\ncycle_period = \"4pi\"\nsettle_tolerance = 1e-3\nmax_settle_cycles = 3\nsettle_signals = [\"f.y\"]\nsettle_energy = {energy}\nsettle_energy_tolerance = 0.1\n\n[algorithm]\nstep = 0.01\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\noffset = 1.0\n",
            fmu("test_faulty")
        )
    };
    for (energy, change, clause) in [
        ("[\"f.z\", \"f.y\"]", 0.0, None),
        ("[\"f.y\", \"f.y\"]", 1.0, Some("; the kinetic energy changed by 1.000e0 of the cycle's work (settle_energy_tolerance 1.0e-1)")),
    ] {
        let sys = system(dir.path(), &scenario(energy));
        let (o, _) = run(&sys, None);
        assert!(matches!(o.status, Status::Completed), "{energy}: {:?}", o.status);
        let (r, signal) = o.settling.as_ref().unwrap_or_else(|| panic!("{energy}: no settling report"));
        assert!(!r.converged && r.cycles == 3 && signal == "f.y", "{energy}: {r:?} in {signal}");
        assert_eq!(r.kinetic_energy_change, Some(change), "{energy}");
        let warning = o.warnings.iter().find(|w| w.starts_with("not periodic after 3 settling cycles")).unwrap_or_else(|| panic!("{energy}: no not-settled warning in {:?}", o.warnings));
        match clause {
            Some(c) => assert!(warning.contains(c), "{energy}: {warning}"),
            None => assert!(!warning.contains("kinetic energy"), "{energy}: {warning}"),
        }
    }
}

/// Records the progress the run reports at every accepted point.
#[derive(Default)]
struct ProgressLog(Vec<(f64, Option<f64>)>);

impl cosim::observer::Observer for ProgressLog {
    fn point(&mut self, view: &cosim::observer::View) {
        self.0.push((view.time, view.progress));
    }
}

/// The share of a cycles run done, as the observers see it: the cycle
/// variable's advance over the whole span of settling and recorded cycles.
/// `test_faulty` `f` with no input has `y = t` (the integral of 1), from 0;
/// with `cycle_variable = "f.y"`, a period of 1, one settling cycle and two
/// recorded, the run ends at y = 3, so at every point the share is t / 3 by
/// hand (and 1 at the end), whether the cycle variable starts at 0 or not.
#[test]
fn a_cycles_runs_progress_is_the_cycle_variables_share_of_the_whole_span() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "[simulation]\ncycles = 2\nsettle_cycles = 1\ncycle_variable = \"f.y\"\ncycle_period = 1.0\n\n[algorithm]\nstep = 0.125\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n",
        fmu("test_faulty")
    );
    let sys = system(dir.path(), &text);
    let mut m = master_for(&sys);
    let mut log = ProgressLog::default();
    let o = m.run(&mut [&mut log]);
    assert!(matches!(o.status, Status::Completed), "{:?}", o.status);
    assert_eq!(log.0.len(), 24, "{:?}", log.0);
    for &(t, p) in &log.0 {
        let p = p.unwrap_or_else(|| panic!("no progress at t = {t}"));
        assert!((p - t / 3.0).abs() < 1e-15, "progress {p} at t = {t}, by hand {}", t / 3.0);
    }
    assert_eq!(log.0.last().unwrap().1, Some(1.0));

    // Adaptive settling (settle_signals = ["f.y"], which never settles: at
    // least 2 and at most 3 settling cycles, then one recorded): while
    // settling the end is estimated from the fewest settling cycles, y = 2 + 1
    // = 3, so the share is t / 3; once settling has ended at y = 3 the end is
    // known, y = 3 + 1, and the share is t / 4 (by hand).
    let adaptive = text.replace("settle_cycles = 1\n", "settle_cycles = 1\nsettle_tolerance = 1e-3\nmax_settle_cycles = 3\nsettle_signals = [\"f.y\"]\n").replace("cycles = 2\n", "cycles = 1\n");
    let sys = system(dir.path(), &adaptive);
    let mut m = master_for(&sys);
    let mut log = ProgressLog::default();
    let o = m.run(&mut [&mut log]);
    assert!(matches!(o.status, Status::Completed), "{:?}", o.status);
    assert_eq!(log.0.len(), 32, "{:?}", log.0);
    for &(t, p) in &log.0 {
        let by_hand = if t < 3.0 { t / 3.0 } else { t / 4.0 };
        let p = p.unwrap_or_else(|| panic!("no progress at t = {t}"));
        assert!((p - by_hand).abs() < 1e-15, "adaptive settling: progress {p} at t = {t}, by hand {by_hand}");
    }
}

/// An algebraic loop whose fixed point has a value 0 converges by the
/// absolute part of the loop tolerance, `tol (1 + |y|)` with tol = 1e-10
/// (`init_tolerance`). Two `test_faulty` units, `z = gain u + offset`:
/// `z_a = 0.5 z_b + 1` and `z_b = 0.5 z_a - 0.5`, fixed point z_a = 1, z_b = 0
/// (by hand). Iterated from the units' first outputs (u = 0: z_a = 1, z_b =
/// -0.5), each sweep multiplies z_b's distance from 0 by 0.5 * 0.5 = 0.25, so
/// z_b changes by 0.375 * 0.25^(k-1) in sweep k and z_a by half of z_b's
/// change the sweep before: all changes within the tolerance first in sweep
/// 17 (z_b's 8.7e-11 <= 1e-10), and in sweep 16 the largest change is z_a's,
/// 0.1875 * 0.25^14 = 6.98e-10 (all by hand). So the run completes with
/// `init_max_iterations` = 17, with z_a = 1 and z_b within 1e-10 of 0, and
/// fails with 16, reporting that change. A purely relative test (`tol |y|`)
/// sees z_b change by three times its size in every sweep and passes only
/// when the values are exact, some 28 sweeps on.
#[test]
fn an_algebraic_loop_with_a_fixed_point_at_zero_converges_by_the_absolute_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let f = fmu("test_faulty");
    let text = |iterations: u32| {
        format!(
            "[simulation]\nstop_time = 0.1\n\n[algorithm]\nstep = 0.05\ninit_max_iterations = {iterations}\n\n[[unit]]\nname = \"a\"\nfmu = \"{f}\"\n[unit.parameters]\ngain = 0.5\noffset = 1.0\n\n[[unit]]\nname = \"b\"\nfmu = \"{f}\"\n[unit.parameters]\ngain = 0.5\noffset = -0.5\n\n[[connection]]\nfrom = \"a.z\"\nto = \"b.u\"\n[[connection]]\nfrom = \"b.z\"\nto = \"a.u\"\n\n[output]\nrecord = [\"a.z\", \"b.z\"]\n"
        )
    };
    let sys = system(dir.path(), &text(17));
    let (o, rec) = run(&sys, None);
    assert!(matches!(o.status, Status::Completed), "{:?}", o.status);
    assert_eq!(rec.rows.len(), 3);
    for (t, r) in rec.times.iter().zip(&rec.rows) {
        assert!((r[0] - 1.0).abs() < 1e-10 && r[1].abs() < 1e-10, "t = {t}: z_a = {}, z_b = {}", r[0], r[1]);
    }
    let sys = system(dir.path(), &text(16));
    match run(&sys, None).0.status {
        Status::Failed(Failure::LoopNotConverged { iterations: 16, residual, time, .. }) => {
            assert!(time == 0.0 && (residual - 0.1875 * 0.25f64.powi(14)).abs() < 1e-20, "residual {residual} at t = {time}")
        }
        other => panic!("{other:?}"),
    }
}

/// `early_return = true` in a system of several units: when that unit returns
/// early the others are rolled back to the step's start, so every unit's
/// state is saved before every step, fixed steps too, and a unit that cannot
/// save its state makes the scenario refused before anything is instantiated,
/// naming both units. FMI 3.0 `test_faulty` copies whose model descriptions
/// declare `mightReturnEarlyFromDoStep` (unit `e`) and no
/// `canGetAndSetFMUState` (unit `g`); the unit never returns early, so the
/// saved states are not restored. Fixed steps of 0.1 s to 0.5 s: five steps,
/// five saves of each unit's state (by hand; without `early_return`, none).
#[test]
fn early_return_in_a_system_of_several_units_saves_every_state_or_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let original = std::path::PathBuf::from(fmu3("test_faulty"));
    let early = dir.path().join("early.fmu");
    fmu_with_description(&original, &early, |t| t.replacen("mightReturnEarlyFromDoStep=\"false\"", "mightReturnEarlyFromDoStep=\"true\"", 1));
    let stuck = dir.path().join("stuck.fmu");
    fmu_with_description(&original, &stuck, |t| t.replacen("canGetAndSetFMUState=\"true\"", "canGetAndSetFMUState=\"false\"", 1));
    let text = |options: &str, other: &std::path::Path| {
        format!(
            "[simulation]\nstop_time = 0.5\n\n[algorithm]\nstep = 0.1\n\n[[unit]]\nname = \"e\"\nfmu = \"{}\"\n{options}\n\n[[unit]]\nname = \"g\"\nfmu = \"{}\"\n",
            early.display(),
            other.display()
        )
    };
    for (options, saves) in [("early_return = true", Some(5)), ("", None)] {
        let sys = system(dir.path(), &text(options, &original));
        let mut m = master_for(&sys);
        let o = m.run(&mut []);
        assert!(matches!(o.status, Status::Completed) && o.macro_steps == 5, "{options}: {:?} after {} steps", o.status, o.macro_steps);
        for (name, stats) in m.call_stats() {
            assert_eq!(stats.count("fmi3GetFMUState"), saves, "{options}: {name}'s saved states");
        }
    }
    let sys = system(dir.path(), &text("early_return = true", &stuck));
    let e = Master::new(&sys, cosim::run::scenario_mode(&sys), false).err().expect("early_return beside a unit that cannot roll back was accepted").to_string();
    assert!(e.contains("early_return = true on unit `e` cannot be honoured") && e.contains("unit `g` cannot save its state"), "{e}");
}

/// An FMI 3.0 unit that returns early at an event, beside one that does not:
/// the Reference FMU BouncingBall (from 1 m at rest, g = 9.81 m/s^2, event
/// mode and `early_return` on) first touches the ground at sqrt(2 / 9.81) =
/// 0.451524 s; the FMU integrates by explicit Euler at its
/// `fixedInternalStepSize` of 1 ms, where after n steps the height is
/// 1 - 9.81e-6 n (n - 1) / 2, at or below 0 first at n = 453 (by hand: 452 *
/// 451 = 203852 < 2 / 9.81e-6 = 203873.6 <= 453 * 452), so it stops at
/// 0.453 s, 1.5 ms after the exact impact. Fixed steps of 0.1 s: the steps to 0.1 ... 0.4 are
/// accepted; the one from 0.4 comes back early at the impact, so the other
/// unit (`test_faulty`, which went on to 0.5) is rolled back and the attempt
/// is rejected as an early return of `ball` at that time, after the step's
/// start; the retry ends exactly there.
#[test]
fn a_unit_returning_early_makes_the_step_end_at_its_event() {
    let dir = tempfile::tempdir().unwrap();
    let ball = reference_fmu_in("COSIM_REFERENCE_FMUS3", "BouncingBall");
    let text = format!(
        "[simulation]\nstop_time = 0.6\n\n[algorithm]\nstep = 0.1\n\n[[unit]]\nname = \"ball\"\nfmu = \"{}\"\nevent_mode = true\nearly_return = true\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n",
        ball.display(),
        fmu3("test_faulty")
    );
    let sys = system(dir.path(), &text);
    let mut m = master_for(&sys);
    let mut exec = Execution::start(&mut m, &mut []);
    for k in 1..=4 {
        match exec.step(&mut []) {
            StepOutcome::Accepted { time, .. } => assert!((time - 0.1 * k as f64).abs() < 1e-12, "step {k} ends at {time}"),
            other => panic!("step {k}: {other:?}"),
        }
    }
    let impact = (2.0f64 / 9.81).sqrt();
    let euler_impact = 0.453;
    let at = match exec.step(&mut []) {
        StepOutcome::Rejected { time, why: Rejection::EarlyReturn { unit, at }, .. } => {
            assert!(time == 0.4 && unit == "ball", "rejected from {time} for {unit}");
            at
        }
        other => panic!("the step over the impact: {other:?}"),
    };
    assert!((at - euler_impact).abs() < 1e-12 && at > impact, "returned early at {at}; explicit Euler's impact at 1 ms steps is {euler_impact}, the exact one {impact}");
    match exec.step(&mut []) {
        StepOutcome::Accepted { time, .. } => assert_eq!(time, at, "the retry ends at the early return"),
        other => panic!("the retry: {other:?}"),
    }
}

/// Gauss-Seidel: a unit stepped after its source gets the source's output
/// over the step, interpolated linearly to its value at the step's end;
/// Jacobi (extrapolation order 0) holds the value at the step's start.
/// `test_faulty` `a` with no input has `y = t`; `b.u = a.y`, and `b.y`
/// integrates `u + 1`. Ten fixed steps of 0.1 s to 1 s, by hand: under
/// Gauss-Seidel `u` is `t` itself, interpolated exactly, so b.y(1) is the
/// integral of 1 + t over [0, 1], 1.5; under Jacobi `u` is held at 0.1 k over
/// step k, b.y(1) = the sum over k = 0..9 of 0.1 (0.1 k + 1) = 1.45.
#[test]
fn gauss_seidel_passes_the_stepped_sources_output_and_jacobi_the_one_before() {
    let dir = tempfile::tempdir().unwrap();
    let f = fmu("test_faulty");
    for (kind, by_hand) in [("gauss-seidel", 1.5), ("jacobi", 1.45)] {
        let text = format!(
            "[simulation]\nstop_time = 1.0\n\n[algorithm]\nkind = \"{kind}\"\nstep = 0.1\n\n[[unit]]\nname = \"a\"\nfmu = \"{f}\"\n\n[[unit]]\nname = \"b\"\nfmu = \"{f}\"\n\n[[connection]]\nfrom = \"a.y\"\nto = \"b.u\"\n"
        );
        let sys = system(dir.path(), &text);
        let mut m = master_for(&sys);
        let o = m.run(&mut []);
        assert!(matches!(o.status, Status::Completed) && o.macro_steps == 10, "{kind}: {:?}", o.status);
        let y = |u: usize| m.outputs()[u][sys.units[u].output_names.iter().position(|n| n == "y").unwrap()];
        assert!((y(0) - 1.0).abs() < 1e-12, "{kind}: a.y = {}", y(0));
        assert!((y(1) - by_hand).abs() < 1e-12, "{kind}: b.y = {}, by hand {by_hand}", y(1));
    }
}

/// A cycles run cut off by its time bound says how many of the requested
/// cycles it did: `test_faulty` `f`'s `y = t` as the cycle variable, a period
/// of 1, five cycles asked and `stop_time = 2.5` as the bound, so 2.5 cycles
/// done at t = 2.5 (by hand: (y - y0) / period = 2.5 / 1).
#[test]
fn a_cycles_run_stopped_by_its_time_bound_counts_the_cycles_done() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "[simulation]\ncycles = 5\ncycle_variable = \"f.y\"\ncycle_period = 1.0\nstop_time = 2.5\n\n[algorithm]\nstep = 0.125\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n",
        fmu("test_faulty")
    );
    let sys = system(dir.path(), &text);
    let mut m = master_for(&sys);
    let mut exec = Execution::start(&mut m, &mut []);
    let mut steps = 0;
    let done = loop {
        match exec.step(&mut []) {
            StepOutcome::Accepted { .. } => steps += 1,
            StepOutcome::Stopped(Stopped::TimeBeforeCycles { done }) => break done,
            other => panic!("{other:?}"),
        }
    };
    assert_eq!((steps, done), (20, 2.5), "20 steps of 0.125 s to 2.5 s, then 2.5 cycles done");
    let o = exec.finish(Status::Completed, &mut []);
    assert!(o.warnings.iter().any(|w| w == "stop time 2.5 s reached after 2.500 of the requested cycles"), "{:?}", o.warnings);
}

/// The call timing: every call counted; the first `TIMED_ATTEMPT_EVERY` (8)
/// attempts timed in full, then one in 8 as a sample whose mean stands for the
/// calls not timed. `test_faulty` sleeps `step_delay` = 2 ms in each fmi2DoStep:
/// 40 fixed steps take at least 40 x 2 ms = 80 ms of fmi2DoStep (the independent
/// value: the sleeps), and the estimate is that plus the wake-up latency
/// (measured: 0.1 ms per sleep at load 2, 3.2 ms at load 7; allowed: 5 ms per
/// sleep, 200 ms more). Measured estimate: 84.1 and 84.5 ms at load 1.2.
#[test]
fn the_first_attempts_and_then_one_in_eight_are_timed_and_the_rest_estimated() {
    let dir = tempfile::tempdir().unwrap();
    let f = fmu("test_faulty");
    let text = format!(
        "[simulation]\nstop_time = 0.4\n\n[algorithm]\nstep = 0.01\n\n\
         [[unit]]\nname = \"sleeper\"\nfmu = \"{f}\"\n[unit.parameters]\nstep_delay = 0.002\n"
    );
    let sys = system(dir.path(), &text);
    let mut m = master_for(&sys);
    let mut exec = Execution::start(&mut m, &mut []);
    while let StepOutcome::Accepted { .. } = exec.step(&mut []) {}
    drop(exec);
    let stats = &m.call_stats()[0].1;
    assert_eq!(stats.count("fmi2DoStep"), Some(40));
    assert_eq!(stats.timed("fmi2DoStep"), Some(12), "attempts 0 to 7 timed, then 8, 16, 24, 32");
    // calls outside the attempts are all timed
    assert_eq!(stats.timed("fmi2ExitInitializationMode"), stats.count("fmi2ExitInitializationMode"));
    let step = stats.times_s()["fmi2DoStep"];
    eprintln!("fmi2DoStep: {step} s estimated for 40 calls of 2 ms sleeps");
    assert!((0.080..0.280).contains(&step), "fmi2DoStep time {step} s, expected 40 x 2 ms");
    assert!(stats.time_s() >= step);
}
