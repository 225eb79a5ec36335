//! Rollback: a controlled run with rejected steps must give results bit-identical
//! to a run that takes the accepted step sizes directly.

mod common;
use common::*;

#[test]
fn rejected_and_retried_steps_leave_no_trace() {
    let dir = tempfile::tempdir().unwrap();
    // A large initial step forces rejections at the start.
    let alg = "extrapolation = 2\nstep = 0.5\nrtol = 1e-5\natol = 1e-7";
    let sys = system(dir.path(), &oscillator(3.0, alg, "", "", ""));
    let (o, rec) = run(&sys, None);
    assert!(o.rejected_steps > 0, "the test needs rejections");
    let (o2, rec2) = run(
        &sys,
        Some(cosim::algorithm::StepMode::Prescribed { steps: rec.steps.clone(), jumps: rec.jumps.clone() }),
    );
    assert_eq!(o2.rejected_steps, 0);
    assert_eq!(o.macro_steps, o2.macro_steps);
    assert_eq!(rec.times.len(), rec2.times.len());
    for ((ta, a), (tb, b)) in rec
        .times
        .iter()
        .zip(&rec.rows)
        .zip(rec2.times.iter().zip(&rec2.rows))
    {
        assert_eq!(ta.to_bits(), tb.to_bits());
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x.to_bits(), y.to_bits(), "t = {ta}: {x} vs {y}");
        }
    }
}
