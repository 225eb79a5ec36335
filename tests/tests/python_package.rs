//! The Python package (python/, `import cosim`) under pytest: its tests
//! (python/tests) and the example notebook (examples/e6.ipynb, executed by
//! nbclient) run in `$COSIM_PYTHON`'s interpreter, which must have the package
//! installed (`.ci/run` does `pip install ./python`). This test exports the
//! FMUs they use, builds the `cosim` binary they compare with, and fails when
//! the interpreter, the package or pytest is missing (it never passes having
//! run nothing), or when the installed package's Python files are not those of
//! python/cosim (an install older than the sources).

use e2e_tests::{cache_dir, cosim_bin, fmu, fmu_dir, python, workspace};
use std::process::Command;

/// What the Python tests and the notebook run: test_faulty and the coupled E6.
const UNITS: [&str; 7] = ["test_faulty", "combustion", "crank_train", "journal_bearing", "piston_skirt", "ring_pack", "ring_pack3"];

#[test]
fn pytest_of_the_python_package_and_the_example_notebook() {
    let py = python();
    let probe = Command::new(&py)
        .args(["-c", "import cosim, pytest, os; print(os.path.dirname(cosim.__file__))"])
        .output()
        .expect("run python");
    assert!(
        probe.status.success(),
        "{} cannot import cosim and pytest: install them with `{} -m pip install ./python -r tests/requirements.txt` (.ci/run does)\n{}",
        py.display(),
        py.display(),
        String::from_utf8_lossy(&probe.stderr)
    );
    let installed = std::path::PathBuf::from(String::from_utf8_lossy(&probe.stdout).trim());
    for e in std::fs::read_dir(workspace().join("python/cosim")).unwrap().flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "py" || x == "pyi") {
            let there = std::fs::read(installed.join(e.file_name())).unwrap_or_default();
            assert_eq!(there, std::fs::read(&p).unwrap(), "{} differs from the installed {}: reinstall with `pip install ./python`", p.display(), installed.display());
        }
    }
    for u in UNITS {
        fmu(u);
    }
    let out = Command::new(&py)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider", "python/tests"])
        .current_dir(workspace())
        .env("COSIM_TEST_FMUS", fmu_dir())
        .env("COSIM_BIN", cosim_bin())
        .env("COSIM_WORKSPACE", workspace())
        .env("COSIM_CACHE_DIR", cache_dir())
        .output()
        .expect("run pytest");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    println!("{text}");
    assert!(out.status.success(), "pytest python/tests failed:\n{text}");
    // pytest exits 5 when it collected nothing; make sure the tests ran.
    assert!(text.contains(" passed"), "pytest ran no test:\n{text}");
}
