//! FMI 2.0 value references are unique only within a base type (FMI 2.0.4
//! section 2.2.7), and FMUs from Dymola and other tools number each type from
//! the same start, so an Integer and a Real variable often share one. The
//! fixture `tests/data/shared_vr` (Real x -> y = 2 x + n, Integer n -> m = n + 1,
//! both numbered 0 and 1) is chained a -> b: the plan (sources, unconnected
//! inputs, feedthrough) must tell the two apart.

use e2e_tests::{c_fmu, cosim, Table};
use std::path::Path;

fn scenario(dir: &Path, settings: &str) -> std::path::PathBuf {
    let fmu = c_fmu(dir, "shared_vr");
    let text = format!(
        "[simulation]\nstop_time = 0.3\n\n[algorithm]\nstep = 0.1\n\n\
         [[unit]]\nname = \"a\"\nfmu = \"{f}\"\n[unit.parameters]\n{settings}\n\n\
         [[unit]]\nname = \"b\"\nfmu = \"{f}\"\n\n\
         [[connection]]\nfrom = \"a.y\"\nto = \"b.x\"\n\n\
         [[connection]]\nfrom = \"a.m\"\nto = \"b.n\"\n",
        f = fmu.display()
    );
    let p = dir.join("s.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn an_integer_and_a_real_sharing_a_value_reference_check_and_run() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "x = 1.5\nn = 3");
    let check = cosim().arg("check").arg(&s).output().unwrap();
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    let out = dir.path().join("out");
    let run = cosim().arg("run").arg(&s).arg("--out").arg(&out).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let t = Table::read(&out.join("results.csv"));
    // By hand: a.y = 2 * 1.5 + 3 = 6, a.m = 4; b.x = 6, b.n = 4, so
    // b.y = 2 * 6 + 4 = 16 and b.m = 5, at every row including t = 0 (direct
    // feedthrough: b's outputs are read after its inputs are set).
    for (col, want) in [("a.y", 6.0), ("a.m", 4.0), ("b.y", 16.0), ("b.m", 5.0)] {
        let v = t.col(col);
        assert!(v.len() >= 4 && v.iter().all(|&x| x == want), "{col}: {v:?}, want {want}");
    }
}

#[test]
fn an_unset_integer_input_is_not_taken_for_the_set_real_of_its_number() {
    // a.x (Real 0) is set, a.n (Integer 0) has no start value and no source.
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "x = 1.5");
    let check = cosim().arg("check").arg(&s).output().unwrap();
    let err = String::from_utf8_lossy(&check.stderr);
    assert_eq!(check.status.code(), Some(2), "{err}");
    assert!(err.contains("input `a.n`") && err.contains("not connected and has no start value"), "{err}");
}
