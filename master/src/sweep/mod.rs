//! Design studies: `cosim sweep SCENARIO --vary UNIT.VAR=v1,v2,...` (lists,
//! their cartesian product) or `--vary UNIT.VAR=lo:hi --samples N` (ranges,
//! sampled by [`design`]).
//!
//! A study is written down before anything runs ([`study`]: `OUT/study.json`,
//! the manifest, and `OUT/<label>/point.json` per point), then every point is
//! a separate `cosim run` child process (so one failing or crashing point
//! never takes the others down), each writing its own folder `OUT/<label>/`
//! with `results.csv`, `summary.json`, the report, its log `run.log` and its
//! exit code `exit_code`. The points run on this machine's cores (backend
//! `local`) or as one Slurm job array ([`slurm`]). The aggregation reads the
//! point folders, whichever backend filled them, and writes `OUT/sweep.json`
//! (each point's label, settings, folder, exit code and state) and, for
//! engine runs, the comparison of `engine-report` (`comparison.md`,
//! `comparison.csv`, `plots/compare_*.png`).
//!
//! Architecture invariant: this module only plans, launches and reads runs;
//! the co-simulation itself is always `cosim run`.

pub mod design;
pub mod slurm;
pub mod study;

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

/// One `--vary UNIT.VAR=lo:hi` argument: a range to sample.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Range {
    /// `UNIT.VAR`, the variable to vary.
    pub target: String,
    /// Lower end.
    pub lo: f64,
    /// Upper end (above `lo`).
    pub hi: f64,
}

/// A `--vary`: a list of values or a range.
#[derive(Clone, Debug, PartialEq)]
pub enum Factor {
    /// `UNIT.VAR=v1,v2,...`.
    List(Vary),
    /// `UNIT.VAR=lo:hi`.
    Range(Range),
}

impl Factor {
    /// The varied `UNIT.VAR`.
    pub fn target(&self) -> &str {
        match self {
            Factor::List(v) => &v.target,
            Factor::Range(r) => &r.target,
        }
    }
}

/// Parse `UNIT.VAR=v1,v2,...` or `UNIT.VAR=lo:hi` (one value with a colon).
pub fn parse_factor(arg: &str) -> Result<Factor, String> {
    let v = parse_vary(arg)?;
    match v.values.as_slice() {
        [one] if one.contains(':') => {
            let (lo, hi) = one.split_once(':').unwrap_or_default();
            let num = |x: &str| x.trim().parse::<f64>().ok().filter(|x| x.is_finite());
            let (Some(lo), Some(hi)) = (num(lo), num(hi)) else {
                return Err(format!("--vary `{arg}`: `{one}` is not a range lo:hi of two finite numbers"));
            };
            if lo >= hi {
                return Err(format!("--vary `{arg}`: the range {lo}:{hi} is empty (lo must be below hi)"));
            }
            Ok(Factor::Range(Range { target: v.target, lo, hi }))
        }
        _ => Ok(Factor::List(v)),
    }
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
pub fn parse_varies(args: &[String]) -> Result<Vec<Factor>, String> {
    let mut out: Vec<Factor> = Vec::new();
    for a in args {
        let v = parse_factor(a)?;
        if out.iter().any(|o| o.target() == v.target()) {
            return Err(format!("--vary `{a}`: `{}` is already varied by an earlier --vary", v.target()));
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

/// Label and folder name of a point, e.g. `crank.crank_offset=0.002`
/// (`point=<index>` when the settings would make a name longer than 200
/// characters). Every label has an `=`, so no other file of a study's folder
/// is taken for a point's.
pub fn label(index: usize, point: &Point) -> String {
    let l: String = point.join(",").chars().map(|c| if c == '/' || c == ' ' { '_' } else { c }).collect();
    if l.len() > 200 || !l.contains('=') {
        format!("point={index}")
    } else {
        l
    }
}

/// The result of one point, as `sweep.json` lists it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// are in its folder) or `not run` (it never started).
    pub state: String,
    /// The failure `summary.json` gives, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Earlier attempts of this point (before a `--resume`), oldest first;
    /// their folders are kept under `OUT/attempts/`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub attempts: Vec<PointResult>,
}

/// The state a `cosim run` exit code stands for.
pub fn state_of(exit_code: i32) -> &'static str {
    match exit_code {
        0 => "ok",
        130 | 143 => "interrupted",
        _ => "failed",
    }
}

/// Run every point with `cosim` (the executable `exe`) on up to `jobs`
/// parallel workers, each into `OUT/<label>/`. After a signal on `interrupt`
/// no point starts, and the running ones get the same signal (each ends at
/// its next communication point and writes its summary). Returns each
/// point's exit code (`None`: not started).
pub fn run_points(exe: &Path, study: &study::Study, points: &[&study::PointSpec], jobs: usize, interrupt: &Interrupt) -> Vec<Option<i32>> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<i32>>> = Mutex::new(vec![None; points.len()]);
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1).min(points.len().max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(point) = points.get(i) else { break };
                if interrupt.signal().is_some() {
                    continue;
                }
                let dir = study.dir(point);
                let code = run_one(exe, study, point, Some(interrupt));
                eprintln!("sweep: {}: {}", point.label, if code == 0 { "ok".to_string() } else { format!("exit code {code} (see {}/run.log)", dir.display()) });
                results.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(code);
            });
        }
    });
    results.into_inner().unwrap_or_else(|p| p.into_inner())
}

/// Run one point: `cosim run SCENARIO --out OUT/<label> --set ...` with its
/// output in `run.log`, then write its exit code to `OUT/<label>/exit_code`
/// and return it. With `forward`, a signal there is passed on to the run
/// once; without (under a scheduler, which signals every process of the
/// task itself), the run gets only the scheduler's.
pub fn run_one(exe: &Path, study: &study::Study, point: &study::PointSpec, forward: Option<&Interrupt>) -> i32 {
    let dir = study.dir(point);
    let code = run_child(exe, study, point, &dir, forward);
    let _ = std::fs::write(dir.join(study::EXIT_CODE), format!("{code}\n"));
    code
}

fn run_child(exe: &Path, study: &study::Study, point: &study::PointSpec, dir: &Path, forward: Option<&Interrupt>) -> i32 {
    if std::fs::create_dir_all(dir).is_err() {
        return -1;
    }
    let Ok(log) = std::fs::File::create(dir.join("run.log")) else { return -1 };
    let Ok(log2) = log.try_clone() else { return -1 };
    let mut cmd = Command::new(exe);
    cmd.args(study.run_args(point));
    // Its own process group when the sweep forwards signals: a Ctrl-C at the
    // terminal reaches the sweep only, which passes it on once (a second
    // signal would end a run at once).
    if forward.is_some() {
        cmd.process_group(0);
    }
    let Ok(mut child) = cmd.stdout(log).stderr(log2).spawn() else { return -1 };
    let mut forwarded = false;
    loop {
        match child.try_wait() {
            Ok(Some(st)) => return st.code().unwrap_or(-1),
            Ok(None) => {}
            Err(_) => return -1,
        }
        if let (Some(sig), false) = (forward.and_then(Interrupt::signal), forwarded) {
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
        assert_eq!(label(3, &p[3]), "crank.crank_offset=0.001,ring.height=0.004");
        assert_eq!(label(7, &vec![format!("crank.x={}", "9".repeat(200))]), "point=7");
    }

    #[test]
    fn ranges_and_lists_combine() {
        let f = parse_varies(&["m1.k=1,2".into(), "m1.c = 0:0.5".into()]).unwrap();
        assert_eq!(f[1], Factor::Range(Range { target: "m1.c".into(), lo: 0.0, hi: 0.5 }));
        let p = design::design_points(&f, Some(3), design::Sampling::Lhs, 1).unwrap();
        assert_eq!(p.len(), 6);
        assert!(p.iter().take(3).all(|q| q[0] == "m1.k=1"));
        assert!(parse_factor("m1.c=0.5:0.1").unwrap_err().contains("empty"));
        assert!(parse_factor("m1.c=a:1").unwrap_err().contains("not a range"));
        assert!(design::design_points(&f, None, design::Sampling::Lhs, 1).unwrap_err().contains("needs --samples"));
        assert!(design::design_points(&f, Some(0), design::Sampling::Sobol, 1).unwrap_err().contains("--samples 0"));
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
