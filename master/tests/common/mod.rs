//! Shared by the master's integration tests: export the test FMUs once per
//! test binary, write scenarios, run the library or the CLI, and the
//! oscillator's reference solutions.
#![allow(dead_code)]

use cosim::algorithm::{Master, Outcome, StepMode};
use cosim::observer::Recorder;
use cosim::scenario::Scenario;
use cosim::system::System;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target"))
}

/// Where the tests' FMU archives are extracted: `<target>/cosim-test-cache`,
/// never the user's cache (`~/.cache/cosim`, the default of
/// `cosim::fmi::import::cache_root`). Tests write only under the build
/// directory and temporary folders.
pub fn cache_dir() -> PathBuf {
    target_dir().join("cosim-test-cache")
}

/// Folder holding test_osc_mass1.fmu, test_osc_mass2.fmu, test_faulty.fmu, test_types.fmu
/// (exported with the `fmu-export` packer, once per test binary). Also points
/// this process's FMU cache (`COSIM_CACHE_DIR`, read by the library when it
/// extracts an archive) at [`cache_dir`]: every test reaches its FMUs through
/// here before it loads one.
pub fn fmus() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| export("cosim-test-fmus", &["test_osc_mass1", "test_osc_mass2", "test_faulty", "test_types"]))
}

/// Export `units` with the `fmu-export` packer (release build) into
/// `<target>/<folder>` and return the folder; also points this process's FMU
/// cache at [`cache_dir`] (see [`fmus`]).
pub fn export(folder: &str, units: &[&str]) -> PathBuf {
    if std::env::var_os("COSIM_CACHE_DIR").is_none() {
        std::env::set_var("COSIM_CACHE_DIR", cache_dir());
    }
    let out = target_dir().join(folder);
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let st = Command::new(cargo)
        .current_dir(workspace())
        .args(["run", "-q", "-p", "fmu-export", "--release", "--"])
        .args(units)
        .arg("--out")
        .arg(&out)
        .status()
        .expect("run the fmu-export packer");
    assert!(st.success(), "fmu-export {units:?} failed");
    out
}

/// Folder holding the FMI 3.0 builds of test_osc_mass1, test_osc_mass2,
/// test_types and test_faulty (`fmu-export --fmi 3`, once per test binary; the same file names
/// as the FMI 2.0 ones, so a folder of their own).
pub fn fmus3() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        fmus();
        let out = target_dir().join("cosim-test-fmus-fmi3");
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let st = Command::new(cargo)
            .current_dir(workspace())
            .args(["run", "-q", "-p", "fmu-export", "--release", "--", "--fmi", "3"])
            .args(["test_osc_mass1", "test_osc_mass2", "test_types", "test_faulty", "--out"])
            .arg(&out)
            .status()
            .expect("run the fmu-export packer");
        assert!(st.success(), "fmu-export --fmi 3 failed");
        out
    })
}

/// The FMI 3.0 build of a test unit (see [`fmus3`]).
pub fn fmu3(name: &str) -> String {
    fmus3().join(format!("{name}.fmu")).display().to_string()
}

/// An unpacked copy (in `d`) of an exported FMI 2.0 test FMU with
/// `canInterpolateInputs="false"`: inputs held over a step, as FMI 3.0 has them.
pub fn non_interpolating(d: &Path, name: &str) -> String {
    let dir = d.join(name);
    let file = std::fs::File::open(fmus().join(format!("{name}.fmu"))).unwrap();
    zip::ZipArchive::new(file).unwrap().extract(&dir).unwrap();
    let p = dir.join("modelDescription.xml");
    let x = std::fs::read_to_string(&p).unwrap();
    assert!(x.contains("canInterpolateInputs=\"true\""));
    std::fs::write(&p, x.replace("canInterpolateInputs=\"true\"", "canInterpolateInputs=\"false\"")).unwrap();
    dir.display().to_string()
}

pub fn fmu(name: &str) -> String {
    fmus().join(format!("{name}.fmu")).display().to_string()
}

/// The oscillator scenario: m1 (mass 1) and m2 (mass 2 + coupling), force/displacement coupling.
pub fn oscillator(
    stop: f64,
    algorithm: &str,
    extra_m1: &str,
    extra_m2: &str,
    output: &str,
) -> String {
    format!(
        r#"[simulation]
stop_time = {stop}

[algorithm]
{algorithm}

[[unit]]
name = "m1"
fmu = "{m1}"
[unit.parameters]
x0 = 1.0
{extra_m1}

[[unit]]
name = "m2"
fmu = "{m2}"
[unit.parameters]
x0 = 0.0
{extra_m2}

[[connection]]
from = "m1.x1"
to = "m2.x1"
[[connection]]
from = "m1.v1"
to = "m2.v1"
[[connection]]
from = "m2.f_c"
to = "m1.f_c"

[output]
record = ["m1.x1", "m2.x2"]
{output}
"#,
        m1 = fmu("test_osc_mass1"),
        m2 = fmu("test_osc_mass2"),
    )
}

/// Build a system from scenario text (written into `dir`).
pub fn system(dir: &Path, text: &str) -> System {
    let path = dir.join("scenario.toml");
    std::fs::write(&path, text).unwrap();
    let s = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    System::build(s).unwrap_or_else(|e| panic!("{e}"))
}

/// Run in memory; `mode` None = the scenario's own.
pub fn run(sys: &System, mode: Option<StepMode>) -> (Outcome, Recorder) {
    let mode = mode.unwrap_or_else(|| cosim::run::scenario_mode(sys));
    let mut m = Master::new(sys, mode, false).unwrap_or_else(|e| panic!("{e}"));
    let mut rec = Recorder::default();
    let outcome = m.run(&mut [&mut rec]);
    (outcome, rec)
}

/// Undamped symmetric oscillator (m1 = m2 = 1, k1 = k2 = 1, kc = 1, x1(0) = 1, x2(0) = 0, at rest):
/// normal modes w1 = 1 (in phase) and w2 = sqrt(3) (anti-phase), so
/// x1 = (cos t + cos sqrt(3) t) / 2 and x2 = (cos t - cos sqrt(3) t) / 2.
pub fn exact(t: f64) -> (f64, f64) {
    let (a, b) = (t.cos(), (3f64.sqrt() * t).cos());
    (0.5 * (a + b), 0.5 * (a - b))
}

/// Largest deviation of (x1, x2) from the exact solution over the recorded rows.
pub fn max_error(rec: &Recorder, reference: impl Fn(f64) -> (f64, f64)) -> f64 {
    rec.times
        .iter()
        .zip(&rec.rows)
        .map(|(&t, r)| {
            let (a, b) = reference(t);
            (r[0] - a).abs().max((r[1] - b).abs())
        })
        .fold(0.0, f64::max)
}

/// Monolithic reference of the general linear two-mass oscillator
/// (x1'' = (-k1 x1 - d1 v1 + f)/m1, x2'' = (-k2 x2 - d2 v2 - f)/m2, f = kc (x2 - x1) + dc (v2 - v1)),
/// classical RK4 with 1e-4 s steps, sampled at `times`.
pub fn monolithic(p: [f64; 8], x10: f64, times: &[f64]) -> Vec<(f64, f64)> {
    let [m1, k1, d1, m2, k2, d2, kc, dc] = p;
    let rhs = |s: [f64; 4]| {
        let f = kc * (s[2] - s[0]) + dc * (s[3] - s[1]);
        [
            s[1],
            (-k1 * s[0] - d1 * s[1] + f) / m1,
            s[3],
            (-k2 * s[2] - d2 * s[3] - f) / m2,
        ]
    };
    let mut s = [x10, 0.0, 0.0, 0.0];
    let mut t = 0.0;
    let mut out = Vec::new();
    for &tt in times {
        while t < tt - 1e-15 {
            let h = (tt - t).min(1e-4);
            let add = |a: [f64; 4], b: [f64; 4], c: f64| {
                [
                    a[0] + c * b[0],
                    a[1] + c * b[1],
                    a[2] + c * b[2],
                    a[3] + c * b[3],
                ]
            };
            let k1v = rhs(s);
            let k2v = rhs(add(s, k1v, h / 2.0));
            let k3v = rhs(add(s, k2v, h / 2.0));
            let k4v = rhs(add(s, k3v, h));
            for i in 0..4 {
                s[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
            t += h;
        }
        out.push((s[0], s[2]));
    }
    out
}

/// Least-squares slope of log(err) against log(h).
pub fn slope(h: &[f64], e: &[f64]) -> f64 {
    let x: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = e.iter().map(|v| v.ln()).collect();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// Errors `errs` at steps `hs` halving each time must fall at order `q`. The
/// local orders `s_k = log2(e_k / e_(k+1))` of an order-q method,
/// `e = C h^q (1 + D h + ...)`, tend to `q` with a deviation `~ D h / (2 ln 2)`
/// that halves with each halving; so their Richardson limit `2 s_n - s_(n-1)`
/// (the O(h) term removed) must equal `q` within its own error estimate
/// `|s_n - s_(n-1)|` (the size of the term removed), and the local orders must
/// approach `q` monotonically. A method of another order, or errors outside the
/// asymptotic range, fail: order 0.65 passes as first order under a +-0.35
/// band, never here.
pub fn assert_converges_at_order(hs: &[f64], errs: &[f64], q: f64) {
    assert!(hs.len() >= 3 && hs.windows(2).all(|w| (w[0] / w[1] - 2.0).abs() < 1e-12), "steps must halve: {hs:?}");
    let s: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    let n = s.len() - 1;
    let limit = 2.0 * s[n] - s[n - 1];
    let estimate = (s[n] - s[n - 1]).abs();
    assert!((limit - q).abs() <= estimate, "local orders {s:?} extrapolate to {limit} (+- {estimate:e}), expected order {q} (errors {errs:?})");
    assert!(s.windows(2).all(|w| (w[1] - q).abs() <= (w[0] - q).abs()), "local orders {s:?} do not approach {q} (errors {errs:?})");
}

/// Run the `cosim` binary.
pub fn cli(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .env("COSIM_CACHE_DIR", cache_dir())
        .args(args)
        .output()
        .expect("run cosim");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Write `text` into `dir/name`; the file's path.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// A run folder's `summary.json`.
pub fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written")).unwrap()
}

/// Compile C `sources` into the shared library `out` with `args` (after the sources).
pub fn cc(out: &Path, sources: &[PathBuf], args: &[&str]) {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let o = Command::new(&cc)
        .args(["-shared", "-fPIC", "-O1", "-o"])
        .arg(out)
        .args(sources)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{cc}`: {e}"));
    assert!(o.status.success(), "{cc} failed: {}", String::from_utf8_lossy(&o.stderr));
}

/// The C fixture `tests/data/<fixture>` (`modelDescription.xml` and
/// `<fixture>.c`) as an unpacked FMU folder `dir/name`, its library built with
/// the extra compiler `args`.
pub fn c_fmu(dir: &Path, fixture: &str, name: &str, args: &[&str]) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(fixture);
    let fmu = dir.join(name);
    let bin = fmu.join("binaries/linux64");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::copy(src.join("modelDescription.xml"), fmu.join("modelDescription.xml")).unwrap();
    cc(&bin.join(format!("{fixture}.so")), &[src.join(format!("{fixture}.c"))], &[args, &["-lm"]].concat());
    fmu
}

/// A built Reference FMU (BSD-2-Clause) from the folder the environment
/// variable `var` names: `COSIM_REFERENCE_FMUS` (FMI 2.0) or
/// `COSIM_REFERENCE_FMUS3` (FMI 3.0), both set by `.ci/run`.
pub fn reference_fmu_in(var: &str, name: &str) -> PathBuf {
    let dir = std::env::var_os(var).map(PathBuf::from).unwrap_or_else(|| {
        panic!("{var} is not set: it names the folder of the built Reference FMUs (`.ci/run` sets it)")
    });
    let f = dir.join(format!("{name}.fmu"));
    assert!(f.is_file(), "{var}={}: no {name}.fmu there", dir.display());
    f
}

/// A copy at `out` of the FMU archive `fmu` with its `modelDescription.xml`
/// replaced by `edit` of it (the library and everything else unchanged).
pub fn fmu_with_description(fmu: &Path, out: &Path, edit: impl Fn(&str) -> String) {
    rewrite_entry(fmu, out, "modelDescription.xml", edit);
}

/// A copy at `out` of the zip archive `archive` (an FMU, an SSP) with the text
/// of its entry `entry` replaced by `edit` of it.
pub fn rewrite_entry(archive: &Path, out: &Path, entry: &str, edit: impl Fn(&str) -> String) {
    use std::io::{Read, Write};
    let mut zip_in = zip::ZipArchive::new(std::fs::File::open(archive).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(out).unwrap());
    for k in 0..zip_in.len() {
        let mut f = zip_in.by_index(k).unwrap();
        let name = f.name().unwrap().to_string();
        let mut bytes = Vec::new();
        f.read_to_end(&mut bytes).unwrap();
        if name == entry {
            bytes = edit(std::str::from_utf8(&bytes).unwrap()).into_bytes();
        }
        w.start_file(name, zip::write::SimpleFileOptions::default()).unwrap();
        w.write_all(&bytes).unwrap();
    }
    w.finish().unwrap();
}
