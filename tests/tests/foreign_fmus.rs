//! FMUs we did not write, run by `cosim` and coupled with ours: one built
//! with pythonfmu (Python inside; no FMU state, no InitialUnknowns), and an
//! FMU container made over our combustion FMU by fmu-manipulation-toolbox.

use e2e_tests::{cosim, fmpy_tool, fmu, libpython, python, write_input, Table};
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
    let mut cmd = cosim();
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
    }
    // The pressure is the combustion model's at the angle it was given, a pure
    // function of theta (combustion::Source::evaluate): the reference is the same
    // FMU driven by fmpy (the independent FMI peer) with those angles as its input
    // table (fmpy interpolates linearly, exact at the table's nodes), row for row
    // by angle. Same binary, same input: equal to round-off (1e-12).
    let input = dir.path().join("theta.csv");
    write_input(&input, &["time", "theta"], &time.iter().zip(&theta).map(|(t, th)| vec![*t, *th]).collect::<Vec<_>>());
    let reference = dir.path().join("reference.csv");
    let stop = format!("{:?}", time[time.len() - 1]);
    fmpy_tool(&py, &["simulate", comb.to_str().unwrap(), "--stop", &stop, "--step", "1e-4", "--input", input.to_str().unwrap(), "--out", reference.to_str().unwrap(), "--output", "theta,p_gas"]);
    let r = Table::read(&reference);
    let mut matched = 0;
    for (th, pr) in r.col("theta").iter().zip(r.col("p_gas")) {
        if let Some(k) = (0..theta.len()).find(|&k| (theta[k] - th).abs() <= 1e-12 * th.abs().max(1.0)) {
            assert!((p[k] - pr).abs() <= 1e-12 * pr.abs(), "theta {th}: cosim {} vs fmpy {pr}", p[k]);
            matched += 1;
        }
    }
    assert!(matched >= 90, "only {matched} angles in common with the fmpy run");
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
    let run = cosim().arg("run").arg(&scenario).arg("--out").arg(&out_dir).output().unwrap();
    let log = format!("{}{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    assert_eq!(run.status.code(), Some(0), "{log}");
    let t = Table::read(&out_dir.join("results.csv"));
    let p = t.col("box.p_gas");
    // The container passes theta = 0.2 rad through to our unit: the pressure is the
    // combustion model's at 0.2 rad (11.5 deg after firing TDC, near the 35 bar
    // peak), a pure function of theta. Reference: our FMU alone, run by cosim with
    // the same theta; the container adds no arithmetic, so equal to round-off.
    let direct = dir.path().join("direct.toml");
    let text = std::fs::read_to_string(&scenario).unwrap().replace("name = \"box\"\nfmu = \"container.fmu\"", "name = \"box\"\nfmu = \"combustion.fmu\"");
    assert!(text.contains("fmu = \"combustion.fmu\""));
    std::fs::write(&direct, text).unwrap();
    let direct_out = dir.path().join("direct_out");
    let run = cosim().arg("run").arg(&direct).arg("--out").arg(&direct_out).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let reference = Table::read(&direct_out.join("results.csv")).col("box.p_gas");
    let p0 = reference[reference.len() - 1];
    assert!(p0 > 30e5 && p0 < 40e5, "the combustion model near its peak: {p0} Pa");
    assert_eq!(p.len(), reference.len());
    for (k, (a, b)) in p.iter().zip(&reference).enumerate().skip(1) {
        assert!((a - b).abs() <= 1e-12 * b.abs(), "row {k}: container {a} vs direct {b}");
    }
}
