//! Design studies: `cosim sweep SCENARIO --vary UNIT.VAR=v1,v2,...`.
//!
//! A sweep is the cartesian product of its `--vary` lists. Every point is a
//! separate `cosim run` child process (so one failing or crashing point
//! never takes the others down), run in parallel on the machine's cores,
//! each writing its own folder `OUT/<label>/` with `results.csv`,
//! `summary.json`, the report and its log `run.log`. After all points, the
//! sweep writes `OUT/sweep.json` (each point's label, settings, folder and
//! exit code) and, for engine runs, the comparison table and overlay plots
//! of `engine-report` (`comparison.md`, `comparison.csv`, `compare_*.png`).
//!
//! Architecture invariant: this module only plans and launches runs; the
//! co-simulation itself is always `cosim run`.

use crate::interrupt::Interrupt;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// One `--vary UNIT.VAR=v1,v2,...` argument.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// `UNIT.VAR`, the variable to vary.
    pub target: String,
    /// Its values, as given (each passed on as `--set UNIT.VAR=value`).
    pub values: Vec<String>,
}

/// Parse `UNIT.VAR=v1,v2,...`.
pub fn parse_vary(arg: &str) -> Result<Vary, String> {
    let (target, values) = arg.split_once('=').ok_or_else(|| format!("--vary `{arg}`: expected UNIT.VAR=v1,v2,..."))?;
    let target = target.trim();
    if !target.contains('.') || target.starts_with('.') || target.ends_with('.') {
        return Err(format!("--vary `{arg}`: `{target}` is not UNIT.VAR"));
    }
    let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
    if values.iter().all(|v| v.is_empty()) {
        return Err(format!("--vary `{arg}`: no values"));
    }
    if let Some(k) = values.iter().position(|v| v.is_empty()) {
        return Err(format!("--vary `{arg}`: value {} is empty (a stray comma?)", k + 1));
    }
    if let Some(v) = values.iter().enumerate().find_map(|(k, v)| values[..k].contains(v).then_some(v)) {
        return Err(format!("--vary `{arg}`: the value `{v}` is given twice"));
    }
    Ok(Vary { target: target.to_string(), values })
}

/// A point of the sweep: the `UNIT.VAR=VALUE` settings it applies.
pub type Point = Vec<String>;

/// Parse every `--vary`; a variable varied twice is refused.
pub fn parse_varies(args: &[String]) -> Result<Vec<Vary>, String> {
    let mut out: Vec<Vary> = Vec::new();
    for a in args {
        let v = parse_vary(a)?;
        if out.iter().any(|o| o.target == v.target) {
            return Err(format!("--vary `{a}`: `{}` is already varied by an earlier --vary", v.target));
        }
        out.push(v);
    }
    Ok(out)
}

/// The cartesian product of the varied lists, first `--vary` slowest.
pub fn points(varies: &[Vary]) -> Vec<Point> {
    let mut out: Vec<Point> = vec![Vec::new()];
    for v in varies {
        out = out
            .into_iter()
            .flat_map(|p| {
                v.values.iter().map(move |x| {
                    let mut q = p.clone();
                    q.push(format!("{}={x}", v.target));
                    q
                })
            })
            .collect();
    }
    out
}

/// Label and folder name of a point, e.g. `crank.crank_offset=0.002`.
pub fn label(point: &Point) -> String {
    point.join(",").chars().map(|c| if c == '/' || c == ' ' { '_' } else { c }).collect()
}

/// The result of one point.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PointResult {
    /// The point's [`label`], also its folder name.
    pub label: String,
    /// Its `UNIT.VAR=value` settings.
    pub settings: Point,
    /// Its run folder, `OUT/<label>/`.
    pub dir: PathBuf,
    /// `cosim run`'s exit code (0 ok, 1 failed after start, 2 bad input,
    /// 130 / 143 interrupted; -1 killed or not started).
    pub exit_code: i32,
    /// `ok`, `failed`, `interrupted` (a signal ended it; its partial results
    /// are in its folder) or `not run` (the sweep was interrupted before it started).
    pub state: &'static str,
}

impl PointResult {
    fn new(label: String, settings: Point, dir: PathBuf, exit_code: i32) -> PointResult {
        let state = match exit_code {
            0 => "ok",
            130 | 143 => "interrupted",
            _ => "failed",
        };
        PointResult { label, settings, dir, exit_code, state }
    }
}

/// Run every point with `cosim` (the executable `exe`) on up to `jobs`
/// parallel workers. After a signal on `interrupt` no point starts, and the
/// running ones get the same signal (each ends at its next communication
/// point and writes its summary); the points not started are `not run`.
pub fn run_points(exe: &Path, scenario: &Path, base: &[String], stop: Option<f64>, points: &[Point], out: &Path, jobs: usize, interrupt: &Interrupt) -> Vec<PointResult> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<PointResult>>> = Mutex::new(vec![None; points.len()]);
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1).min(points.len().max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(point) = points.get(i) else { break };
                let label = label(point);
                let dir = out.join(&label);
                let result = if interrupt.signal().is_some() {
                    PointResult { state: "not run", ..PointResult::new(label, point.clone(), dir, -1) }
                } else {
                    let code = run_one(exe, scenario, base, stop, point, &dir, interrupt);
                    eprintln!("sweep: {label}: {}", if code == 0 { "ok".to_string() } else { format!("exit code {code} (see {}/run.log)", dir.display()) });
                    PointResult::new(label, point.clone(), dir, code)
                };
                results.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(result);
            });
        }
    });
    results.into_inner().unwrap_or_else(|p| p.into_inner()).into_iter().flatten().collect()
}

fn run_one(exe: &Path, scenario: &Path, base: &[String], stop: Option<f64>, point: &Point, dir: &Path, interrupt: &Interrupt) -> i32 {
    if std::fs::create_dir_all(dir).is_err() {
        return -1;
    }
    let Ok(log) = std::fs::File::create(dir.join("run.log")) else { return -1 };
    let Ok(log2) = log.try_clone() else { return -1 };
    let mut cmd = Command::new(exe);
    cmd.arg("run").arg(scenario).arg("--out").arg(dir);
    for s in base.iter().chain(point) {
        cmd.arg("--set").arg(s);
    }
    if let Some(t) = stop {
        cmd.arg("--stop").arg(t.to_string());
    }
    // Its own process group: a Ctrl-C at the terminal reaches the sweep only,
    // which passes it on once (a second signal would end a run at once).
    cmd.process_group(0);
    let Ok(mut child) = cmd.stdout(log).stderr(log2).spawn() else { return -1 };
    let mut forwarded = false;
    loop {
        match child.try_wait() {
            Ok(Some(st)) => return st.code().unwrap_or(-1),
            Ok(None) => {}
            Err(_) => return -1,
        }
        if let (Some(sig), false) = (interrupt.signal(), forwarded) {
            forwarded = true;
            if let (Ok(sig), Ok(pid)) = (nix::sys::signal::Signal::try_from(sig), i32::try_from(child.id())) {
                let _ = nix::sys::signal::kill(nix::unistd::Pid::from_raw(pid), sig);
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_of_two_lists_in_order() {
        let a = parse_vary("crank.crank_offset=0,0.001").unwrap();
        let b = parse_vary("ring.height = 0.003, 0.004").unwrap();
        let p = points(&[a, b]);
        assert_eq!(p.len(), 4);
        assert_eq!(p[1], vec!["crank.crank_offset=0".to_string(), "ring.height=0.004".to_string()]);
        assert_eq!(label(&p[3]), "crank.crank_offset=0.001,ring.height=0.004");
    }

    #[test]
    fn bad_vary_arguments_are_refused() {
        assert!(parse_vary("crank.x").unwrap_err().contains("expected"));
        assert!(parse_vary("x=1,2").unwrap_err().contains("not UNIT.VAR"));
        assert!(parse_vary("crank.x=").unwrap_err().contains("no values"));
        assert!(parse_vary("crank.x=1,2,").unwrap_err().contains("value 3 is empty"));
        assert!(parse_vary("crank.x=1,1").unwrap_err().contains("given twice"));
        let twice = ["crank.x=1".to_string(), "crank.x=2".to_string()];
        assert!(parse_varies(&twice).unwrap_err().contains("already varied"));
    }
}
