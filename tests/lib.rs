//! Test support shared by the end-to-end and interoperability tests: the
//! workspace root, exporting FMUs once per test process, and running the
//! fmpy tool script (`tests/fmpy_tool.py`) in the project's Python venv.
//!
//! Units use this from their own `tests/fmpy.rs`, to compare the unit's Rust
//! physics (the linked unit library) with what fmpy computes through its FMU.
//!
//! Architecture invariant: links no unit crate.

#![forbid(unsafe_code)]
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ has a parent").to_path_buf()
}

/// The build directory: `CARGO_TARGET_DIR`, else `<workspace>/target`.
fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| workspace().join("target"))
}

/// Where test FMUs go: `<target>/test-fmus`.
pub fn fmu_dir() -> PathBuf {
    target_dir().join("test-fmus")
}

/// Where the FMI 3.0 test FMUs go: `<target>/test-fmus-fmi3` (the same file names as the FMI 2.0 ones).
pub fn fmu3_dir() -> PathBuf {
    target_dir().join("test-fmus-fmi3")
}

/// Where the `cosim` runs of the tests extract FMU archives:
/// `<target>/cosim-test-cache`, never the user's `~/.cache/cosim` (tests write
/// only under the build directory and temporary folders).
pub fn cache_dir() -> PathBuf {
    target_dir().join("cosim-test-cache")
}

/// A `cosim` command (the binary of [`cosim_bin`]) extracting into [`cache_dir`].
pub fn cosim() -> Command {
    let mut c = Command::new(cosim_bin());
    c.env("COSIM_CACHE_DIR", cache_dir());
    c
}

/// Export `unit` (release build) once per test process and return the `.fmu` path.
pub fn fmu(unit: &str) -> PathBuf {
    fmu_version(unit, fmu_export::pack::FmiVersion::Fmi2)
}

/// Export `unit` as an FMI 3.0 FMU (release build, into [`fmu3_dir`]) once per test process.
pub fn fmu3(unit: &str) -> PathBuf {
    fmu_version(unit, fmu_export::pack::FmiVersion::Fmi3)
}

fn fmu_version(unit: &str, fmi: fmu_export::pack::FmiVersion) -> PathBuf {
    static DONE: OnceLock<Mutex<HashMap<(String, fmu_export::pack::FmiVersion), PathBuf>>> = OnceLock::new();
    let done = DONE.get_or_init(|| Mutex::new(HashMap::new()));
    let mut done = done.lock().unwrap_or_else(|p| p.into_inner());
    let key = (unit.to_string(), fmi);
    if let Some(p) = done.get(&key) {
        return p.clone();
    }
    let out_dir = match fmi {
        fmu_export::pack::FmiVersion::Fmi2 => fmu_dir(),
        fmu_export::pack::FmiVersion::Fmi3 => fmu3_dir(),
    };
    let opts = fmu_export::pack::PackOptions { workspace: workspace(), out_dir, target_dir: None, release: true, fmi };
    let files = fmu_export::pack::pack(&[unit.to_string()], &opts).unwrap_or_else(|e| panic!("exporting `{unit}` ({fmi:?}) failed: {e}"));
    done.insert(key, files[0].clone());
    files[0].clone()
}

/// The Python interpreter with fmpy: `COSIM_PYTHON`, else `<workspace>/.venv/bin/python`.
/// A test whose peer is missing fails, naming what is missing and how to get
/// it: it never passes having run nothing.
pub fn python() -> PathBuf {
    let p = std::env::var_os("COSIM_PYTHON").map(PathBuf::from).unwrap_or_else(|| workspace().join(".venv/bin/python"));
    if p.exists() {
        return p;
    }
    panic!(
        "no Python with fmpy at {}: create it with `python3 -m venv .venv && .venv/bin/pip install -r tests/requirements.txt` \
         (or set COSIM_PYTHON); `.ci/run` does it",
        p.display()
    );
}

/// Run `tests/fmpy_tool.py ARGS...`; returns stdout, panics with stderr on failure.
pub fn fmpy_tool(python: &Path, args: &[&str]) -> String {
    let script = workspace().join("tests/fmpy_tool.py");
    let out = Command::new(python).arg(&script).args(args).output().expect("run python");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "fmpy_tool.py {args:?} failed ({}):\n{stdout}\n{stderr}", out.status);
    stdout
}

/// A CSV written by `fmpy_tool.py simulate` or `cosim run` (`results.csv`):
/// header and rows, fields per RFC 4180 (String columns quoted).
pub struct Table {
    pub columns: Vec<String>,
    /// Each field as a number (NaN for a String or an unreadable field).
    pub rows: Vec<Vec<f64>>,
    /// Each field's text (unquoted).
    pub text: Vec<Vec<String>>,
}

impl Table {
    pub fn read(path: &Path) -> Table {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines();
        let fields = |l: &str| engine_report::csv_fields(l).into_iter().map(|(f, _)| f).collect::<Vec<String>>();
        let columns = fields(lines.next().unwrap_or("")).into_iter().map(|s| s.trim().to_string()).collect();
        let text: Vec<Vec<String>> = lines.filter(|l| !l.trim().is_empty()).map(fields).collect();
        let rows = text.iter().map(|r| r.iter().map(|c| c.trim().parse::<f64>().unwrap_or(f64::NAN)).collect()).collect();
        Table { columns, rows, text }
    }
    fn index(&self, name: &str) -> usize {
        self.columns.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column `{name}` in {:?}", self.columns))
    }
    pub fn col(&self, name: &str) -> Vec<f64> {
        let i = self.index(name);
        self.rows.iter().map(|r| r[i]).collect()
    }
    /// A column's fields as text (a String column's values).
    pub fn text_col(&self, name: &str) -> Vec<String> {
        let i = self.index(name);
        self.text.iter().map(|r| r[i].clone()).collect()
    }
}

/// Write an input signal table for `fmpy_tool.py simulate --input`.
pub fn write_input(path: &Path, columns: &[&str], rows: &[Vec<f64>]) {
    let mut s = columns.join(",");
    s.push('\n');
    for r in rows {
        let cells: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    std::fs::write(path, s).expect("write input table");
}

/// The standard fmpy checks every unit passes: `fmpy.validation` reports no
/// problem, two instances in one process are independent, and a get/set FMU
/// state round trip (and serialize/deserialize) continues bit-identically.
/// `inputs` are constant input values `name=value` used while stepping.
pub fn standard_fmpy_checks(unit: &str, step: f64, steps: usize, inputs: &[(&str, f64)]) {
    fmpy_checks_of(&fmu(unit), step, steps, inputs);
}

/// [`standard_fmpy_checks`] of the unit's FMI 3.0 FMU, and fmpy's simulation
/// of it equal to that of the FMI 2.0 FMU: the same calls (start values, the
/// Real inputs of `inputs` as sinusoids around their values, steps, outputs)
/// through `fmi3*` instead of `fmi2*`, so every recorded output must be the
/// same bit for bit; where the unit provides directional derivatives, the
/// Jacobian of its Real outputs by its Real inputs after the steps must be
/// the same bit for bit too. Returns what the comparison printed.
pub fn fmi3_fmpy_checks(unit: &str, step: f64, steps: usize, inputs: &[(&str, f64)]) -> String {
    fmi3_fmpy_checks_differentiating(unit, step, steps, inputs, &[])
}

/// [`fmi3_fmpy_checks`] with the Jacobian compared on the outputs `jacobian`
/// only (a unit may differentiate some outputs only); empty: every Real output.
pub fn fmi3_fmpy_checks_differentiating(unit: &str, step: f64, steps: usize, inputs: &[(&str, f64)], jacobian: &[&str]) -> String {
    let fmu3 = fmu3(unit);
    fmpy_checks_of(&fmu3, step, steps, inputs);
    let py = python();
    let fmu2 = fmu(unit);
    let mut args: Vec<String> = vec!["compare".into(), fmu2.display().to_string(), fmu3.display().to_string()];
    args.extend(["--step".into(), format!("{step:?}"), "--steps".into(), format!("{steps}")]);
    for (n, v) in inputs {
        args.push("--set".into());
        args.push(format!("{n}={v:?}"));
    }
    if !jacobian.is_empty() {
        args.extend(["--jacobian".into(), jacobian.join(",")]);
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = fmpy_tool(&py, &refs);
    assert!(out.contains("IDENTICAL"), "{out}");
    out
}

fn fmpy_checks_of(fmu: &Path, step: f64, steps: usize, inputs: &[(&str, f64)]) {
    let py = python();
    let fmu = fmu.to_str().expect("utf-8 path");
    let out = fmpy_tool(&py, &["validate", fmu]);
    assert!(out.contains("VALID"), "{out}");
    let set: Vec<String> = inputs.iter().map(|(n, v)| format!("{n}={v:?}")).collect();
    let mut args = vec!["roundtrip", fmu, "--step", &format!("{step:?}"), "--steps", &format!("{steps}")]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
    for s in &set {
        args.push("--set".into());
        args.push(s.clone());
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = fmpy_tool(&py, &refs);
    // Our units declare canSerializeFMUstate, so the serialized round trip must have run too.
    assert!(out.contains("ROUNDTRIP IDENTICAL") && out.contains("SERIALIZE IDENTICAL") && out.contains("INSTANCES INDEPENDENT"), "{out}");
}

/// The `cosim` binary, built in release mode once per test process.
pub fn cosim_bin() -> PathBuf {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| release_bin("cosim", "cosim")).clone()
}

/// Binary `bin` of workspace package `package`, built in release mode into the target folder.
pub fn release_bin(package: &str, bin: &str) -> PathBuf {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let target = target_dir();
    let status = Command::new(cargo)
        .args(["build", "--release", "-p", package, "--bin", bin, "--target-dir"])
        .arg(&target)
        .current_dir(workspace())
        .status()
        .expect("run cargo");
    assert!(status.success(), "building {bin} failed");
    target.join("release").join(bin)
}

/// The shared library of the Python interpreter `python` (for LD_PRELOAD of
/// FMUs that embed Python, such as those built by pythonfmu).
pub fn libpython(python: &Path) -> Option<PathBuf> {
    let out = Command::new(python)
        .args(["-c", "import sysconfig, os; print(os.path.join(sysconfig.get_config_var('LIBDIR'), sysconfig.get_config_var('LDLIBRARY')))"])
        .output()
        .ok()?;
    let p = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    p.exists().then_some(p)
}

/// The outputs a journal-bearing FMU is compared on, in this order.
pub const BEARING_OUTPUTS: [&str; 7] = ["fx", "fy", "torque", "attitude_angle", "eccentricity_ratio", "film_load", "asperity_load"];

/// fmpy simulates the journal-bearing FMU `unit` (default parameters) along a
/// whirl orbit over one revolution at 1800 rpm inside the 30 um clearance
/// (eccentricity ratio 0.1 .. 0.86, with its exact velocities and a speed
/// ripple), and every row's [`BEARING_OUTPUTS`] must equal `rust` evaluated at
/// that row's `[x, y, vx, vy, omega]` to 1e-9 relative (the FMU runs the same
/// code; only the CSV round trip of the inputs separates them).
pub fn fmpy_whirl_orbit_equals(unit: &str, rust: impl Fn([f64; 5]) -> [f64; 7]) {
    let py = python();
    let fmu = fmu(unit);
    let dir = tempfile::tempdir().expect("temporary folder");
    let (w, c) = (188.5, 30e-6);
    let rows: Vec<Vec<f64>> = (0..=340)
        .map(|k| {
            let t = k as f64 * 1e-4;
            let (s, co) = (w * t).sin_cos();
            vec![t, c * (0.1 + 0.4 * co), c * (-0.5 + 0.2 * s), -0.4 * c * w * s, 0.2 * c * w * co, w + 20.0 * s]
        })
        .collect();
    let inputs = ["x", "y", "vx", "vy", "omega"];
    let input = dir.path().join("in.csv");
    write_input(&input, &["time", "x", "y", "vx", "vy", "omega"], &rows);
    let out = dir.path().join("out.csv");
    let cols = [&inputs[..], &BEARING_OUTPUTS[..]].concat().join(",");
    let fmu = fmu.to_str().expect("utf-8 path");
    fmpy_tool(&py, &["simulate", fmu, "--stop", "0.034", "--step", "1e-4", "--input", input.to_str().unwrap(), "--out", out.to_str().unwrap(), "--output", &cols]);
    let t = Table::read(&out);
    assert!(t.rows.len() > 300, "fmpy wrote {} rows", t.rows.len());
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-9);
    for k in 0..t.rows.len() {
        let expected = rust(inputs.map(|name| t.col(name)[k]));
        for (name, v) in BEARING_OUTPUTS.iter().zip(expected) {
            assert!(close(t.col(name)[k], v), "{unit} row {k} {name}: fmpy {} vs rust {v}", t.col(name)[k]);
        }
    }
}

/// What the Reference-FMU suites (FMI 2.0 and 3.0, and the model-exchange
/// tests) share: fmpy's run of one FMU, scenario text, and bit-for-bit columns.
pub mod reference {
    use super::{fmpy_tool, Table};
    use std::path::Path;

    /// fmpy's co-simulation of `fmu` alone at the fixed step `h` (its default
    /// outputs; arrays one column per element), written to `dir/<label>_fmpy.csv`.
    pub fn fmpy_alone(py: &Path, dir: &Path, label: &str, fmu: &Path, stop: f64, h: f64) -> Table {
        let out = dir.join(format!("{label}_fmpy.csv"));
        fmpy_tool(py, &["simulate", fmu.to_str().unwrap(), "--stop", &format!("{stop:?}"), "--step", &format!("{h:?}"), "--out", out.to_str().unwrap()]);
        Table::read(&out)
    }

    /// A scenario's `[[unit]]` table for `fmu`.
    pub fn unit(name: &str, fmu: &Path) -> String {
        format!("\n[[unit]]\nname = \"{name}\"\nfmu = \"{}\"\n", fmu.display())
    }

    /// A scenario's `[simulation]` and `[algorithm]`: Jacobi, inputs held, fixed step `h` to `stop`.
    pub fn header(stop: f64, h: f64) -> String {
        format!("[simulation]\nstop_time = {stop:?}\n\n[algorithm]\nkind = \"jacobi\"\nextrapolation = 0\nstep = {h:?}\n")
    }

    /// Column `ours` of `a` equals column `theirs` of `b` bit for bit, row by row.
    pub fn same_bits(model: &str, a: &Table, ours: &str, b: &Table, theirs: &str) {
        let (x, y) = (a.col(ours), b.col(theirs));
        assert_eq!(x.len(), y.len(), "{model}: {ours} has {} rows, fmpy's {theirs} {}", x.len(), y.len());
        for (k, (p, q)) in x.iter().zip(&y).enumerate() {
            assert!(p.to_bits() == q.to_bits(), "{model}: {ours} = {p:e} but fmpy's {theirs} = {q:e} in row {k} (t = {})", a.col("time")[k]);
        }
    }
}

/// The FMU folder of the C fixture `tests/tests/data/<name>` (`<name>.c` and
/// `modelDescription.xml`), compiled with `$CC` (else `cc`) into `dir/<name>`.
pub fn c_fmu(dir: &Path, name: &str) -> PathBuf {
    let data = workspace().join("tests/tests/data");
    let src = data.join(name);
    let fmu = dir.join(name);
    let bin = fmu.join("binaries/linux64");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::copy(src.join("modelDescription.xml"), fmu.join("modelDescription.xml")).unwrap();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .args(["-shared", "-fPIC", "-O1", "-I"])
        .arg(&data)
        .arg("-o")
        .arg(bin.join(format!("{name}.so")))
        .arg(src.join(format!("{name}.c")))
        .arg("-lm")
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{cc}`: {e}"));
    assert!(out.status.success(), "{cc} failed: {}", String::from_utf8_lossy(&out.stderr));
    fmu
}

/// What the model-exchange tests (`tests/model_exchange.rs` for FMI 2.0,
/// `tests/model_exchange_fmi3.rs` for FMI 3.0) share: the Reference FMUs,
/// `cosim run` of a scenario, fmpy's CVode run, BouncingBall's closed form.
pub mod me {
    use super::{cosim_bin, fmpy_tool, python, Table};
    use std::path::{Path, PathBuf};
    use std::process::Command;

    /// `model` in the folder of built Reference FMUs that `var` names
    /// (`COSIM_REFERENCE_FMUS` for FMI 2.0, `COSIM_REFERENCE_FMUS3` for FMI 3.0).
    pub fn reference_fmu(var: &str, model: &str) -> PathBuf {
        let Some(dir) = std::env::var_os(var).map(PathBuf::from) else {
            panic!(
                "{var} is not set: it names the folder of the Reference FMUs built for FMI {} \
                 (`.ci/run` builds them with cmake and sets it; by hand: `.ci/build-reference-fmus <Reference-FMUs sources> target/reference-fmus [3]` \
                 and `export {var}=$PWD/target/reference-fmus`)",
                if var.ends_with('3') { "3.0" } else { "2.0" }
            )
        };
        let f = dir.join(format!("{model}.fmu"));
        assert!(f.is_file(), "{var}={}: no {model}.fmu there", dir.display());
        f
    }

    /// An unpacked copy of `fmu` named `label` without its `<CoSimulation>` element: a model-exchange-only FMU.
    pub fn me_only(fmu: &Path, label: &str, dir: &Path) -> PathBuf {
        let out = dir.join(format!("{label}_me_only"));
        let file = std::fs::File::open(fmu).unwrap();
        zip::ZipArchive::new(file).unwrap().extract(&out).unwrap();
        let md = out.join("modelDescription.xml");
        let xml = std::fs::read_to_string(&md).unwrap();
        let a = xml.find("<CoSimulation").unwrap();
        // `<CoSimulation .../>` (FMI 3.0) or `<CoSimulation ...>...</CoSimulation>` (FMI 2.0).
        let b = match (xml.find("</CoSimulation>"), xml[a..].find("/>")) {
            (Some(e), _) => e + "</CoSimulation>".len(),
            (None, Some(e)) => a + e + 2,
            (None, None) => panic!("no end of <CoSimulation> in {}", md.display()),
        };
        std::fs::write(&md, format!("{}{}", &xml[..a], &xml[b..])).unwrap();
        out
    }

    /// `cosim run` of `scenario` in `dir`: exit code, results (when written), summary, log.
    pub fn run(dir: &Path, name: &str, scenario: &str) -> (i32, Option<Table>, serde_json::Value, String) {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, scenario).unwrap();
        let out = dir.join(format!("{name}_out"));
        let r = Command::new(cosim_bin()).arg("run").arg(&path).arg("--out").arg(&out).env("COSIM_CACHE_DIR", dir.join("cache")).output().unwrap();
        let log = format!("{}{}", String::from_utf8_lossy(&r.stdout), String::from_utf8_lossy(&r.stderr));
        let summary = std::fs::read_to_string(out.join("summary.json")).map(|s| serde_json::from_str(&s).unwrap()).unwrap_or(serde_json::Value::Null);
        let results = out.join("results.csv");
        (r.status.code().unwrap_or(-1), results.is_file().then(|| Table::read(&results)), summary, log)
    }

    /// [`run`], which must succeed: results and summary.
    pub fn ok_run(dir: &Path, name: &str, scenario: &str) -> (Table, serde_json::Value) {
        let (code, t, s, log) = run(dir, name, scenario);
        assert_eq!(code, 0, "{name}: {log}");
        (t.unwrap(), s)
    }

    /// A scenario's `[[unit]]` table for `fmu`, with `extra` keys.
    pub fn unit(name: &str, fmu: &Path, extra: &str) -> String {
        format!("\n[[unit]]\nname = \"{name}\"\nfmu = \"{}\"\n{extra}\n", fmu.display())
    }

    /// fmpy's model-exchange run (CVode to `rtol`) of `fmu` (called `label`), output every `h`.
    #[allow(clippy::too_many_arguments)]
    pub fn fmpy_me(dir: &Path, fmu: &Path, label: &str, stop: f64, h: f64, rtol: f64, start: &[&str]) -> Table {
        let out = dir.join(format!("{label}_fmpy_me.csv"));
        let (stop, h, rtol) = (format!("{stop:?}"), format!("{h:?}"), format!("{rtol:e}"));
        // CVode's steps per output interval raised from fmpy's 500 (too few for a
        // reference run at rtol 1e-12 through VanDerPol's jump); where 500 suffice nothing changes.
        let mut args = vec!["simulate", fmu.to_str().unwrap(), "--stop", &stop, "--step", &h, "--out", out.to_str().unwrap(), "--me", "--rtol", &rtol, "--max-steps", "1000000"];
        for s in start {
            args.extend(["--start", s]);
        }
        fmpy_tool(&python(), &args);
        Table::read(&out)
    }

    /// fmpy's value of `col` at each of `times`: its last row at that time (fmpy also
    /// records the points before and after each event).
    pub fn fmpy_at(t: &Table, col: &str, times: &[f64]) -> Vec<f64> {
        let (tt, v) = (t.col("time"), t.col(col));
        times
            .iter()
            .map(|&x| {
                let i = tt.iter().rposition(|&y| (y - x).abs() < 1e-9 * x.abs().max(1.0)).unwrap_or_else(|| panic!("fmpy has no row at t = {x}"));
                v[i]
            })
            .collect()
    }

    /// Stair (`fmu`, the version's call names starting with `v`) as a
    /// model-exchange unit: counter = 1 from t = 0, +1 at each time event
    /// t = 1, 2, ... (nextEventTime), terminateSimulation at counter = 10
    /// (t = 9 s). On a grid through the events (0.25) the value at t = n is
    /// the one after the event; on one across them (0.3) each step that
    /// contains an event ends after it.
    pub fn stair_steps_at_whole_seconds(dir: &Path, fmu: &Path, v: &str) {
        for h in [0.25, 0.3] {
            let (r, sum) = ok_run(dir, &format!("stair_{h}"), &(super::reference::header(10.0, h) + &unit("s", fmu, "kind = \"model-exchange\"")));
            for (t, c) in r.col("time").iter().zip(r.col("s.counter")) {
                assert_eq!(c, 1.0 + (t + 1e-9).floor().min(9.0), "h = {h}: counter at t = {t}");
            }
            assert_eq!(sum["status"], "terminated", "{sum}");
            let end = sum["stop_time"].as_f64().unwrap();
            assert!((9.0..9.0 + h).contains(&end), "h = {h}: stopped at {end}");
            assert_eq!(sum["instances"]["s"]["calls"][format!("{v}EnterEventMode")], serde_json::json!(9), "{}", sum["instances"]["s"]);
        }
    }

    /// BouncingBall's bounce times in closed form. Start values from its description:
    /// h0 = 1 m, v0 = 0, g = -9.81 m/s^2, e = 0.7, and v_min = 0.1 m/s (the ball stays
    /// down once it would leave the ground slower). Falling from rest: t1 = sqrt(2 h0 / |g|),
    /// impact speed v1 = |g| t1; after bounce k it leaves at e^k v1 and lands again
    /// 2 e^k v1 / |g| later: t_{k+1} = t_k + 2 e^k v1 / |g|, while e^k v1 >= v_min.
    pub fn analytic_bounces() -> Vec<f64> {
        let (h0, g, e, v_min) = (1.0f64, 9.81f64, 0.7f64, 0.1f64);
        let t1 = (2.0 * h0 / g).sqrt();
        let v1 = g * t1;
        let mut t = vec![t1];
        let mut k = 1;
        while e.powi(k) * v1 >= v_min {
            let last = *t.last().unwrap();
            t.push(last + 2.0 * e.powi(k) * v1 / g);
            k += 1;
        }
        t
    }

    /// The bounce times a run shows: at the first sample (t, h, v) after each bounce (v
    /// rose), the ball has flown tau = t - t_b with h = v tau + |g| tau^2 / 2 (ballistic
    /// flight from the ground, v the velocity at the sample), so
    /// tau = (sqrt(v^2 + 2 |g| h) - v) / |g|.
    pub fn bounces_seen(r: &Table, prefix: &str) -> Vec<f64> {
        let g = 9.81;
        let (t, h, v) = (r.col("time"), r.col(&format!("{prefix}.h")), r.col(&format!("{prefix}.v")));
        (1..t.len())
            .filter(|&i| v[i] > v[i - 1] + 1e-9 && v[i] > 0.0)
            .map(|i| t[i] - ((v[i] * v[i] + 2.0 * g * h[i]).sqrt() - v[i]) / g)
            .collect()
    }
}
