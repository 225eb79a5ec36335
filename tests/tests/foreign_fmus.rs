//! FMUs we did not write, run by `cosim` and coupled with ours: one built
//! with pythonfmu (Python inside; no FMU state, no InitialUnknowns), and an
//! FMU container made over our combustion FMU by fmu-manipulation-toolbox.

use e2e_tests::{cosim_bin, fmu, libpython, python, Table};
use std::path::Path;
use std::process::Command;

const RAMP: &str = r#"
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class CrankRamp(Fmi2Slave):
    """Crank angle ramp theta = omega * t, written in Python."""

    description = "theta = omega * t"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.omega = 188.49555921538757
        self.theta = 0.0
        self.register_variable(Real("omega", causality=Fmi2Causality.parameter, variability="fixed"))
        self.register_variable(Real("theta", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.theta = self.omega * (current_time + step_size)
        return True
"#;

fn build_python_fmu(py: &Path, dir: &Path) -> std::path::PathBuf {
    std::fs::write(dir.join("crank_ramp.py"), RAMP).unwrap();
    let bin = py.parent().unwrap().join("pythonfmu");
    let out = Command::new(&bin).args(["build", "-f", "crank_ramp.py"]).current_dir(dir).output().expect("run pythonfmu");
    assert!(out.status.success(), "pythonfmu build failed: {}", String::from_utf8_lossy(&out.stderr));
    dir.join("CrankRamp.fmu")
}

#[test]
fn a_pythonfmu_unit_drives_our_combustion_unit() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    let ramp = build_python_fmu(&py, dir.path());
    let comb = fmu("combustion");
    let scenario = dir.path().join("ramp.toml");
    std::fs::write(
        &scenario,
        format!(
            r#"
[simulation]
stop_time = 0.01

[algorithm]
kind = "gauss-seidel"
extrapolation = 0
step = 1e-4

[[unit]]
name = "ramp"
fmu = "{}"

[[unit]]
name = "combustion"
fmu = "{}"

[[connection]]
from = "ramp.theta"
to = "combustion.theta"

[output]
interval = 1e-4
"#,
            ramp.display(),
            comb.display()
        ),
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let mut cmd = Command::new(cosim_bin());
    cmd.arg("run").arg(&scenario).arg("--out").arg(&out_dir);
    if let Some(lib) = libpython(&py) {
        // The pythonfmu binary expects the Python runtime in the host process.
        cmd.env("LD_PRELOAD", lib);
    }
    // pythonfmu imports its slave module from the venv's site-packages.
    let site = Command::new(&py).args(["-c", "import site; print(site.getsitepackages()[0])"]).output().unwrap();
    cmd.env("PYTHONPATH", String::from_utf8_lossy(&site.stdout).trim());
    let run = cmd.output().unwrap();
    let log = format!("{}{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    assert_eq!(run.status.code(), Some(0), "{log}");
    // The importer accepts the missing InitialUnknowns, and the missing FMU-state support, with warnings.
    assert!(log.to_lowercase().contains("initialunknowns"), "{log}");
    // Any run gets its time-series plots (contract: plots under DIR/plots/).
    assert!(out_dir.join("plots/timeseries.png").exists() && out_dir.join("plots/timeseries.svg").exists());
    let t = Table::read(&out_dir.join("results.csv"));
    let theta = t.col("ramp.theta");
    let p = t.col("combustion.p_gas");
    assert!(theta.len() >= 90);
    // theta = omega t from the Python unit; Gauss-Seidel gives combustion the new value.
    let time = t.col("time");
    for k in 1..time.len() {
        assert!((theta[k] - 188.49555921538757 * time[k]).abs() < 1e-9, "row {k}");
        assert!(p[k] > 0.5e5 && p[k] < 40e5);
    }
}

#[test]
fn an_fmu_container_over_our_fmu_runs_in_cosim() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(fmu("combustion"), dir.path().join("combustion.fmu")).unwrap();
    std::fs::write(dir.path().join("c.json"), r#"{"name": "container.fmu", "fmu": ["combustion.fmu"], "step_size": 0.0001}"#).unwrap();
    let tool = py.parent().unwrap().join("fmucontainer");
    let out = Command::new(&tool).args(["-container", "c.json"]).current_dir(dir.path()).output().expect("run fmucontainer");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let scenario = dir.path().join("c.toml");
    std::fs::write(
        &scenario,
        r#"
[simulation]
stop_time = 0.005

[algorithm]
kind = "jacobi"
extrapolation = 0
step = 1e-4

[[unit]]
name = "box"
fmu = "container.fmu"
[unit.parameters]
theta = 0.2

[output]
interval = 1e-4
"#,
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let run = Command::new(cosim_bin()).arg("run").arg(&scenario).arg("--out").arg(&out_dir).output().unwrap();
    let log = format!("{}{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    assert_eq!(run.status.code(), Some(0), "{log}");
    let t = Table::read(&out_dir.join("results.csv"));
    let p = t.col("box.p_gas");
    // The container passes theta = 0.2 rad through to our unit: the pressure
    // there is the combustion model's value (about 35 bar near 11 deg ATDC).
    assert!(p.iter().skip(1).all(|&x| x > 30e5 && x < 40e5), "{:?}", &p[..3]);
}
