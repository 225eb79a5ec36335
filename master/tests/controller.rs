//! The step controller end to end: it always makes progress (the Reference
//! VanDerPol, whose output is a staircase of its fixed internal steps, under
//! error control with output points on its grid: issue #31's run that never
//! ended), and it tests the start like any other step (a `step` 1,000 times
//! too large is rejected and shrunk, issue #34).
//!
//! The VanDerPol test needs the FMI 2.0 Reference FMUs (`COSIM_REFERENCE_FMUS`)
//! and fmpy (`COSIM_PYTHON`); without them it fails, saying so.

mod common;
use common::*;
use cosim::observer::{Observer, StepEvent};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn reference_fmu(name: &str) -> PathBuf {
    reference_fmu_in("COSIM_REFERENCE_FMUS", name)
}

/// A `[[unit]]`-and-connections scenario of VanDerPol -> Feedthrough (issue #31).
fn vanderpol(algorithm: &str) -> String {
    format!(
        r#"[simulation]
stop_time = 20.0

[algorithm]
kind = "jacobi"
extrapolation = 1
step = 0.01
{algorithm}

[output]
interval = 0.01

[[unit]]
name = "vdp"
fmu = "{vdp}"

[[unit]]
name = "ft"
fmu = "{ft}"

[[connection]]
from = "vdp.x0"
to = "ft.Float64_continuous_input"

[[connection]]
from = "vdp.x1"
to = "ft.Float64_discrete_input"
"#,
        vdp = reference_fmu("VanDerPol").display(),
        ft = reference_fmu("Feedthrough").display(),
    )
}

/// `cosim run` of `text` in `dir`; killed (and the test failed) if it has not
/// ended after `guard` - the run that never ended is what is tested, so a
/// loop must fail the test, not hang it. Returns results and summary.
fn run_guarded(dir: &Path, name: &str, text: &str, guard: Duration) -> (Vec<String>, Vec<Vec<f64>>, serde_json::Value) {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    let out = dir.join(name);
    let mut child = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .env("COSIM_CACHE_DIR", cache_dir())
        .arg("run")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > guard {
            child.kill().unwrap();
            child.wait().unwrap();
            let summary = std::fs::read_to_string(out.join("summary.json")).unwrap_or_default();
            panic!("{name}: still running after {guard:?} (a controller loop?); {summary}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(0), "{name}: {err}");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let (names, rows) = read_csv(&out.join("results.csv"));
    (names, rows, summary)
}

/// The numeric columns of a `results.csv` (or fmpy's CSV): names and rows.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names: Vec<String> = lines.next().unwrap().split(',').map(|s| s.trim_matches('"').to_string()).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.trim_matches('"').parse::<f64>().unwrap_or(f64::NAN)).collect())
        .collect();
    (names, rows)
}

fn column(names: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let j = names.iter().position(|n| n == name).unwrap_or_else(|| panic!("no column {name} in {names:?}"));
    rows.iter().map(|r| r[j]).collect()
}

#[test]
fn a_staircase_output_under_error_control_ends_and_matches_the_fixed_step_run_and_fmpy() {
    let dir = tempfile::tempdir().unwrap();
    // Before the fix this run never ended: at t = 6.78899 s the jump bisection's
    // retry of 0.001 s was stretched onto the output point 0.00101 s away, the
    // step just rejected, and the retries were not counted (2,000,000 rejections
    // in 10 s). The guard is a hang detector, not a speed claim: the run takes
    // 0.07 s (measured), the fixed-step run 0.03 s.
    let guard = Duration::from_secs(120);
    let (names, rows, sum) = run_guarded(dir.path(), "controlled", &vanderpol("rtol = 1e-4"), guard);
    let (fnames, frows, fsum) = run_guarded(dir.path(), "fixed", &vanderpol(""), guard);
    assert_eq!(sum["status"], "completed", "{sum}");
    assert_eq!(sum["stop_time"], 20.0);
    let (steps, rejected) = (sum["macro_steps"].as_u64().unwrap(), sum["rejected_steps"].as_u64().unwrap());
    let fixed_steps = fsum["macro_steps"].as_u64().unwrap();
    assert_eq!(fixed_steps, 2000);
    // Attempts (fmi2DoStep calls per unit) against the fixed-step run's 2,000:
    // measured 10,802 accepted + 3,982 rejected = 14,784, 7.4x (every internal
    // step of VanDerPol is a jump of x0, located to jump_resolution = 1e-3 s).
    let attempts = steps + rejected;
    eprintln!("controlled: {steps} steps + {rejected} rejected = {attempts} attempts; fixed: {fixed_steps}");
    assert!(attempts <= 3 * 14_784, "{attempts} attempts");
    // The output points (every 0.01 s) are on VanDerPol's internal grid, so the
    // controlled run's x0 there is the fixed-step run's, and fmpy's (the FMU
    // alone at its own 0.01 s, an independent master): measured bit-identical.
    let t = column(&names, &rows, "time");
    let tf = column(&fnames, &frows, "time");
    assert_eq!(t.len(), tf.len());
    let py = std::env::var_os("COSIM_PYTHON").map(PathBuf::from).expect("COSIM_PYTHON is not set: the Python with fmpy (`.ci/run` sets it)");
    let fmpy_csv = dir.path().join("fmpy.csv");
    let tool = workspace().join("tests/fmpy_tool.py");
    let vdp = reference_fmu("VanDerPol");
    let o = Command::new(&py)
        .arg(&tool)
        .args(["simulate", vdp.to_str().unwrap(), "--stop", "20.0", "--step", "0.01", "--out", fmpy_csv.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "fmpy: {}", String::from_utf8_lossy(&o.stderr));
    let (pnames, prows) = read_csv(&fmpy_csv);
    let (tp, xp) = (column(&pnames, &prows, "time"), column(&pnames, &prows, "x0"));
    assert_eq!(tp.len(), t.len());
    let amplitude = xp.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (name, theirs) in [("fixed", column(&fnames, &frows, "vdp.x0")), ("fmpy", xp.clone())] {
        for col in ["vdp.x0", "ft.Float64_continuous_output"] {
            let ours = column(&names, &rows, col);
            let worst = ours.iter().zip(&theirs).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            // Within 1 % of the amplitude asked; measured 0 (bit-identical).
            assert!(worst <= 1e-12 * amplitude, "{col} against {name}: {worst:e} of amplitude {amplitude}");
        }
    }
    for (a, b) in t.iter().zip(&tp) {
        assert!((a - b).abs() <= 1e-9, "times {a} vs fmpy {b}");
    }
}

/// Every attempt, in order: (accepted, step).
#[derive(Default)]
struct Attempts(Vec<(bool, f64)>);

impl Observer for Attempts {
    fn step(&mut self, e: &StepEvent) {
        self.0.push((e.accepted, e.step));
    }
}

#[test]
fn a_step_a_thousand_times_too_large_is_rejected_at_the_start_and_the_run_stays_accurate() {
    // The two-mass oscillator (closed form `exact`: normal modes 1 and sqrt(3)
    // rad/s). rtol 1e-3 from a sound start step (1e-3 s) and from one 1,000
    // times larger (1 s, about a sixth of the slow period): before the fix the
    // first step (order-1 extrapolation needs two points) was accepted untested.
    let dir = tempfile::tempdir().unwrap();
    let run_from = |step: f64| {
        let alg = format!("extrapolation = 1\nstep = {step}\nrtol = 1e-3\natol = 1e-5");
        let sys = system(dir.path(), &oscillator(10.0, &alg, "", "", ""));
        let mode = cosim::run::scenario_mode(&sys);
        let mut m = cosim::algorithm::Master::new(&sys, mode, false).unwrap();
        let mut rec = cosim::observer::Recorder::default();
        let mut att = Attempts::default();
        let o = m.run(&mut [&mut rec, &mut att]);
        assert!(matches!(o.status, cosim::algorithm::Status::Completed), "{:?}", o.status);
        (max_error(&rec, exact), o, att.0)
    };
    let (e_good, o_good, _) = run_from(1e-3);
    let (e_big, o_big, attempts) = run_from(1.0);
    eprintln!(
        "start 1e-3: error {e_good:e}, {} steps, {} rejected; start 1: error {e_big:e}, {} steps, {} rejected; first attempts {:?}",
        o_good.macro_steps,
        o_good.rejected_steps,
        o_big.macro_steps,
        o_big.rejected_steps,
        &attempts[..attempts.len().min(6)]
    );
    // The first attempt, 1 s, is rejected, and shrunk until the step passes.
    let first_accept = attempts.iter().position(|a| a.0).unwrap();
    assert!(first_accept >= 1, "{attempts:?}");
    assert!(attempts[first_accept].1 < 0.1, "first accepted step {}", attempts[first_accept].1);
    assert!(o_big.rejected_steps >= first_accept as u64);
    // Against the closed form, the too-large start ends as accurate as the sound one
    // (measured: 4.0227e-4 from both starts, ratio 1.000003; 18 rejections, 5 of
    // them at the start, 1 -> 0.2 -> ... -> 3.2e-4 s). With the first step accepted
    // untested (the code before) the 1 s start ended with an error of 0.29, 720x.
    assert!(e_big < 1e-3, "start 1 s: error {e_big:e}");
    assert!(e_big <= 3.0 * e_good.max(1e-12), "start 1 s: error {e_big:e}, start 1e-3 s: {e_good:e}");
    // summary.json counts the start's rejections like any other.
    let path = dir.path().join("big.toml");
    std::fs::write(&path, oscillator(10.0, "extrapolation = 1\nstep = 1.0\nrtol = 1e-3\natol = 1e-5", "", "", "")).unwrap();
    let out = dir.path().join("big_out");
    let (code, _, err) = cli(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let sum: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sum["rejected_steps"].as_u64(), Some(o_big.rejected_steps), "{sum}");
    assert_eq!(sum["macro_steps"].as_u64(), Some(o_big.macro_steps));
}
