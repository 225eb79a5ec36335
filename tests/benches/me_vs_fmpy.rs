//! Model-exchange units beside fmpy: the same FMU (FMI 2.0, model exchange),
//! the same `rtol` and output grid, run by `cosim` (the master's wrapper,
//! `solver = "bdf" | "rk45"`, with its default `atol = 1e-3 rtol` times each
//! state's nominal) and by fmpy (CVode, with fmpy's `atol = rtol` times each
//! state's nominal). Prints a Markdown table:
//! wall time (the best of 3; `cosim`: `summary.json` `wall_time_s`, the run
//! without process start; fmpy: around `simulate_fmu`, which includes its
//! extraction and loading of the FMU), right-hand-side evaluations
//! (`fmi2GetDerivatives` calls: `cosim`'s call counts; fmpy's counted by a call
//! logger in a separate run; CVode allowed 10^6 steps per output interval) and the global error: the largest error at the
//! output points over the solution's scale, in units of `rtol`, against the
//! closed form (the lag `tests/tests/data/lag_me`, Dahlquist) or against fmpy's
//! CVode at rtol 1e-12 (VanDerPol).
//!
//! `cargo bench -p e2e-tests --bench me_vs_fmpy` with `COSIM_REFERENCE_FMUS` and
//! `COSIM_PYTHON` set as for the tests; `book/src/explanation/model-exchange-solver.md` has its output.

use e2e_tests::{cosim_bin, fmpy_tool, python, Table};
use std::path::{Path, PathBuf};
use std::process::Command;

/// What a run is compared with.
#[derive(Clone, Copy)]
enum Exact {
    /// A closed form of time.
    Closed(fn(f64) -> f64),
    /// fmpy's CVode at rtol 1e-12.
    Cvode,
}

struct Case {
    model: &'static str,
    solver: &'static str,
    stop: f64,
    step: f64,
    rtol: f64,
    params: &'static [(&'static str, f64)],
    col: &'static str,
    exact: Exact,
    scale: f64,
}

fn lag(t: f64) -> f64 {
    if t < 0.1 {
        0.0
    } else {
        1.0 - (-10.0 * (t - 0.1)).exp()
    }
}

fn decay(t: f64) -> f64 {
    (-t).exp()
}

#[allow(clippy::too_many_arguments)]
const fn case(model: &'static str, solver: &'static str, stop: f64, step: f64, rtol: f64, col: &'static str, exact: Exact, scale: f64) -> Case {
    Case { model, solver, stop, step, rtol, params: &[], col, exact, scale }
}

const VDP: &[(&str, f64)] = &[("mu", 1000.0)];

const CASES: [Case; 27] = [
    case("lag_me", "bdf", 1.0, 1e-3, 1e-6, "v", Exact::Closed(lag), 1.0),
    case("lag_me", "bdf", 1.0, 1e-2, 1e-6, "v", Exact::Closed(lag), 1.0),
    case("lag_me", "bdf", 1.0, 0.1, 1e-6, "v", Exact::Closed(lag), 1.0),
    case("lag_me", "bdf", 10.0, 1.0, 1e-6, "v", Exact::Closed(lag), 1.0),
    case("lag_me", "bdf", 10.0, 10.0, 1e-6, "v", Exact::Closed(lag), 1.0),
    case("lag_me", "bdf", 1.0, 1e-3, 1e-8, "v", Exact::Closed(lag), 1.0),
    case("lag_me", "bdf", 1.0, 0.1, 1e-8, "v", Exact::Closed(lag), 1.0),
    case("Dahlquist", "bdf", 10.0, 1e-3, 1e-4, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 0.01, 1e-4, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 0.1, 1e-4, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 1.0, 1e-4, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 10.0, 1e-4, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 1e-3, 1e-6, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 0.01, 1e-6, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 0.1, 1e-6, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 1.0, 1e-6, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 10.0, 1e-6, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 1e-3, 1e-8, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 0.01, 1e-8, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 0.1, 1e-8, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 1.0, 1e-8, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "bdf", 10.0, 10.0, 1e-8, "x", Exact::Closed(decay), 1.0),
    case("Dahlquist", "rk45", 10.0, 0.1, 1e-6, "x", Exact::Closed(decay), 1.0),
    Case { params: VDP, ..case("VanDerPol", "bdf", 1000.0, 10.0, 1e-6, "x0", Exact::Cvode, 2.0) },
    Case { params: VDP, ..case("VanDerPol", "bdf", 1000.0, 10.0, 1e-8, "x0", Exact::Cvode, 2.0) },
    Case { params: VDP, ..case("VanDerPol", "bdf", 1000.0, 1.0, 1e-6, "x0", Exact::Cvode, 2.0) },
    Case { params: VDP, ..case("VanDerPol", "bdf", 1000.0, 0.1, 1e-6, "x0", Exact::Cvode, 2.0) },
];

/// fmpy's CVode run; returns the table and the wall time printed by the tool.
fn fmpy_run(py: &Path, fmu: &Path, c: &Case, rtol: f64, out: &Path, extra: &[&str]) -> (Table, f64, String) {
    let (stop, step, rtol) = (format!("{:?}", c.stop), format!("{:?}", c.step), format!("{rtol:e}"));
    let starts: Vec<String> = c.params.iter().map(|(n, v)| format!("{n}={v:?}")).collect();
    let mut args = vec!["simulate", fmu.to_str().unwrap(), "--stop", &stop, "--step", &step, "--out", out.to_str().unwrap(), "--me", "--rtol", &rtol];
    for s in &starts {
        args.extend(["--start", s.as_str()]);
    }
    // CVode's steps per output interval raised from fmpy's 500 (too few for VanDerPol's
    // jump at rtol 1e-8 and for the reference runs); where 500 suffice nothing changes.
    args.extend(["--max-steps", "1000000"]);
    args.extend(extra);
    let o = fmpy_tool(py, &args);
    let w: f64 = o.split(" in ").nth(1).and_then(|s| s.split_whitespace().next()).and_then(|s| s.parse().ok()).unwrap_or(f64::NAN);
    (Table::read(out), w, o)
}

/// The largest error at `times` (rows of `t` at those times) in units of `rtol` of the scale.
fn error(t: &Table, col: &str, exact: &dyn Fn(f64) -> f64, c: &Case) -> f64 {
    t.col("time").iter().zip(t.col(col)).map(|(tt, x)| (x - exact(*tt)).abs()).fold(0.0, f64::max) / c.scale / c.rtol
}

fn main() {
    let dir = std::env::var_os("COSIM_REFERENCE_FMUS").map(PathBuf::from).expect("COSIM_REFERENCE_FMUS is not set (see tests/tests/model_exchange.rs)");
    let py = python();
    let tmp = tempfile::tempdir().unwrap();
    let lag = e2e_tests::c_fmu(tmp.path(), "lag_me");
    println!("| FMU | grid s | rtol | cosim solver | cosim wall s | cosim RHS | cosim error (rtol) | CVode wall s | CVode RHS | CVode error (rtol) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for c in &CASES {
        let fmu = if c.model == "lag_me" { lag.clone() } else { dir.join(format!("{}.fmu", c.model)) };
        let params: String = c.params.iter().map(|(n, v)| format!("{n} = {v:?}\n")).collect();
        let scenario = format!(
            "[simulation]\nstop_time = {:?}\n\n[algorithm]\nkind = \"jacobi\"\nextrapolation = 0\nstep = {:?}\n\n[[unit]]\nname = \"u\"\nfmu = \"{}\"\nkind = \"model-exchange\"\nsolver = \"{}\"\nrtol = {:e}\n[unit.parameters]\n{params}",
            c.stop, c.step, fmu.display(), c.solver, c.rtol
        );
        let path = tmp.path().join("s.toml");
        std::fs::write(&path, scenario).unwrap();
        let (mut ours_wall, mut ours_rhs) = (f64::INFINITY, 0);
        let out = tmp.path().join("out");
        for _ in 0..3 {
            let r = Command::new(cosim_bin()).arg("run").arg(&path).arg("--out").arg(&out).env("COSIM_CACHE_DIR", tmp.path().join("cache")).output().unwrap();
            assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
            let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
            ours_wall = ours_wall.min(s["wall_time_s"].as_f64().unwrap());
            ours_rhs = s["instances"]["u"]["calls"]["fmi2GetDerivatives"].as_u64().unwrap();
        }
        let ours = Table::read(&out.join("results.csv"));
        let csv = tmp.path().join("fmpy.csv");
        let mut fm_wall = f64::INFINITY;
        let mut theirs = None;
        for _ in 0..3 {
            let (t, w, _) = fmpy_run(&py, &fmu, c, c.rtol, &csv, &[]);
            fm_wall = fm_wall.min(w);
            theirs = Some(t);
        }
        let theirs = theirs.unwrap();
        let (_, _, o) = fmpy_run(&py, &fmu, c, c.rtol, &csv, &["--count-calls"]);
        let calls: serde_json::Value = o.lines().find_map(|l| l.strip_prefix("CALLS ")).map(|j| serde_json::from_str(j).unwrap()).unwrap_or_default();
        let fm_rhs = calls["fmi2GetDerivatives"].as_u64().unwrap_or(0);
        let (e_ours, e_theirs) = match c.exact {
            Exact::Closed(f) => (error(&ours, &format!("u.{}", c.col), &f, c), error(&theirs, c.col, &f, c)),
            Exact::Cvode => {
                let (r, _, _) = fmpy_run(&py, &fmu, c, 1e-12, &tmp.path().join("ref.csv"), &[]);
                let (rt, rx) = (r.col("time"), r.col(c.col));
                let at = |t: f64| rt.iter().rposition(|&y| (y - t).abs() < 1e-9).map(|i| rx[i]).unwrap_or(f64::NAN);
                (error(&ours, &format!("u.{}", c.col), &at, c), error(&theirs, c.col, &at, c))
            }
        };
        println!(
            "| {} | {} | {:e} | {} | {ours_wall:.4} | {ours_rhs} | {e_ours:.2} | {fm_wall:.4} | {fm_rhs} | {e_theirs:.2} |",
            c.model, c.step, c.rtol, c.solver
        );
    }
}
