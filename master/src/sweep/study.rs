//! A study on disk: the manifest `OUT/study.json` (scenario, settings, design,
//! backend, every point, every Slurm submission), one `OUT/<label>/point.json`
//! per point (its settings and the exact `cosim run` command line), and what
//! is read back from the point folders: each point's state, whichever backend
//! ran it, for `sweep.json`, `cosim sweep status` and `--resume`.
//!
//! Writes only inside the study's folder.

use super::design::Sampling;
use super::slurm::{SlurmOptions, Submission};
use super::{Point, PointResult};
use serde::{Deserialize, Serialize};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// The manifest's file name in the study folder.
pub const MANIFEST: &str = "study.json";
/// The file in a point's folder holding its `cosim run` exit code.
pub const EXIT_CODE: &str = "exit_code";
/// The aggregated result in the study folder.
pub const SWEEP_JSON: &str = "sweep.json";
/// The failure of a Slurm task that ended without a `summary.json` or an exit code.
pub const LEFT_QUEUE: &str = "left the Slurm queue without a result";

/// Where the points run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Child processes on this machine.
    Local,
    /// One Slurm job array, one task per point, and a dependent aggregation job.
    Slurm,
}

impl std::str::FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Backend, String> {
        match s {
            "local" => Ok(Backend::Local),
            "slurm" => Ok(Backend::Slurm),
            _ => Err(format!("--backend `{s}`: expected local or slurm")),
        }
    }
}

/// How the points were made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DesignSpec {
    /// The `--vary` arguments as given.
    pub vary: Vec<String>,
    /// `--samples` (sampled designs only).
    pub samples: Option<usize>,
    /// `--design` (used with ranges).
    pub sampling: Sampling,
    /// `--seed`.
    pub seed: u64,
    /// The varied `UNIT.VAR`, in `--vary` order: the study's parameters.
    pub parameters: Vec<String>,
}

/// One point of a study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointSpec {
    /// Its number, 0-based: the Slurm array task id.
    pub index: usize,
    /// Its folder name ([`super::label`]).
    pub label: String,
    /// Its `UNIT.VAR=value` settings (besides the study's `set`).
    pub settings: Point,
    /// Earlier attempts (kept when `--resume` reran it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub attempts: Vec<PointResult>,
}

/// The manifest, `OUT/study.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// Format of this file.
    pub format: u32,
    /// The scenario file, absolute.
    pub scenario: PathBuf,
    /// SHA-256 of the scenario file when the study was written (a resume refuses a changed scenario).
    pub scenario_sha256: String,
    /// The `cosim` executable that runs the points, absolute.
    pub cosim: PathBuf,
    /// The study folder, absolute.
    pub out: PathBuf,
    /// Settings applied to every point (`--set`).
    pub set: Vec<String>,
    /// `--stop`, if given.
    pub stop: Option<f64>,
    /// `--isolate-all`: every point runs every unit in its own host process.
    #[serde(default)]
    pub isolate_all: bool,
    /// The design.
    pub design: DesignSpec,
    /// The response the comparison picks the best point by (`min:NAME` / `max:NAME`).
    pub best: Option<String>,
    /// The backend of the last submission.
    pub backend: Backend,
    /// `sbatch` options (Slurm backend).
    pub slurm: SlurmOptions,
    /// Every Slurm submission, in order.
    #[serde(default)]
    pub submissions: Vec<Submission>,
    /// The process id of the local sweep running the study, while it runs.
    #[serde(default)]
    pub local_pid: Option<u32>,
    /// The points.
    pub points: Vec<PointSpec>,
}

/// SHA-256 of a file, hex.
pub fn sha256(path: &Path) -> Result<String, String> {
    use sha2::{Digest, Sha256};
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect())
}

/// `path` made absolute against the current folder (not resolving links).
pub fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

fn write_atomic(path: &Path, text: &str) -> Result<(), String> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, text).and_then(|_| std::fs::rename(&tmp, path)).map_err(|e| format!("{}: {e}", path.display()))
}

fn read_json(path: &Path) -> Option<serde_json::Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

impl Study {
    /// A point's folder.
    pub fn dir(&self, p: &PointSpec) -> PathBuf {
        self.out.join(&p.label)
    }

    /// The arguments of the point's `cosim run` (after the executable).
    pub fn run_args(&self, p: &PointSpec) -> Vec<OsString> {
        let mut a: Vec<OsString> = vec!["run".into(), self.scenario.clone().into(), "--out".into(), self.dir(p).into()];
        for s in self.set.iter().chain(&p.settings) {
            a.push("--set".into());
            a.push(s.into());
        }
        if let Some(t) = self.stop {
            a.push("--stop".into());
            a.push(t.to_string().into());
        }
        if self.isolate_all {
            a.push("--isolate-all".into());
        }
        a
    }

    /// Read `OUT/study.json`.
    pub fn read(out: &Path) -> Result<Study, String> {
        let path = out.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e} (not a study folder written by cosim sweep?)", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Write the manifest (atomically: a reader never sees half of it).
    pub fn write(&self) -> Result<(), String> {
        std::fs::create_dir_all(&self.out).map_err(|e| format!("{}: {e}", self.out.display()))?;
        write_atomic(&self.out.join(MANIFEST), &serde_json::to_string_pretty(self).unwrap_or_default())
    }

    /// Write every point's `point.json` (settings and command line), creating its folder.
    pub fn write_points(&self) -> Result<(), String> {
        for p in &self.points {
            let dir = self.dir(p);
            std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            let mut command: Vec<String> = vec![self.cosim.display().to_string()];
            command.extend(self.run_args(p).iter().map(|a| a.to_string_lossy().into_owned()));
            let doc = serde_json::json!({ "index": p.index, "label": p.label, "scenario": self.scenario, "set": self.set, "settings": p.settings, "stop": self.stop, "command": command });
            write_atomic(&dir.join("point.json"), &serde_json::to_string_pretty(&doc).unwrap_or_default())?;
        }
        Ok(())
    }

    /// What the point's folder says about it now.
    pub fn result(&self, p: &PointSpec) -> PointResult {
        let dir = self.dir(p);
        let code: Option<i32> = std::fs::read_to_string(dir.join(EXIT_CODE)).ok().and_then(|s| s.trim().parse().ok());
        let summary = read_json(&dir.join("summary.json"));
        let status = summary.as_ref().and_then(|s| s["status"].as_str().map(str::to_string));
        let error = summary.as_ref().and_then(|s| s["failure"]["message"].as_str().map(str::to_string));
        let (exit_code, state, error) = match (code, status.as_deref()) {
            (Some(c), _) => (c, super::state_of(c).to_string(), error),
            (None, Some("completed" | "terminated")) => (0, "ok".to_string(), None),
            (None, Some(s @ ("failed" | "interrupted"))) => (-1, s.to_string(), error),
            _ if dir.join("run.log").exists() => (-1, "failed".to_string(), Some("no exit code and no summary: the run was killed".into())),
            _ => (-1, "not run".to_string(), None),
        };
        PointResult { label: p.label.clone(), settings: p.settings.clone(), dir, exit_code, state, error, attempts: p.attempts.clone() }
    }

    /// Whether the point's latest Slurm submission was accepted (it went into the queue).
    pub fn submitted(&self, index: usize) -> bool {
        self.submissions.iter().rev().find(|s| s.indices.contains(&index)).is_some_and(|s| s.state == "submitted")
    }

    /// [`Study::result`] of a point the scheduler no longer lists (its array
    /// has ended, or `squeue` does not show its task): submitted, and no
    /// `summary.json` and no exit code in its folder, it left the queue
    /// without a result: `failed`, with what its folder tells ([`LEFT_QUEUE`]).
    /// A point whose folder is gone (deleted to be rerun) stays `not run`.
    pub fn result_off_queue(&self, p: &PointSpec) -> PointResult {
        let mut r = self.result(p);
        let dir = self.dir(p);
        let nothing = !dir.join(EXIT_CODE).exists() && !dir.join("summary.json").exists();
        if self.backend != Backend::Slurm || !self.submitted(p.index) || !nothing || !dir.join("point.json").exists() {
            return r;
        }
        r.state = "failed".into();
        r.error = Some(if dir.join("run.log").exists() {
            format!("{LEFT_QUEUE}: the run was killed (time limit past the grace period, node failure, or scancel)")
        } else {
            format!("{LEFT_QUEUE}: it never started (cancelled, or its node failed)")
        });
        r
    }

    /// Whether the point has a successful `summary.json` (completed or
    /// stopped by a unit) and no failing exit code.
    pub fn succeeded(&self, p: &PointSpec) -> bool {
        let r = self.result(p);
        r.state == "ok" && read_json(&self.dir(p).join("summary.json")).is_some_and(|s| matches!(s["status"].as_str(), Some("completed" | "terminated")))
    }

    /// Before a point is rerun: its folder, if any, moves to
    /// `OUT/attempts/<label>/<n>/` and what it held is kept in the manifest.
    pub fn archive_attempt(&mut self, index: usize) -> Result<(), String> {
        let Some(p) = self.points.iter().find(|p| p.index == index).cloned() else { return Ok(()) };
        let dir = self.dir(&p);
        if !dir.exists() {
            return Ok(());
        }
        let mut r = self.result(&p);
        r.attempts.clear();
        let to = self.out.join("attempts").join(&p.label).join((p.attempts.len() + 1).to_string());
        std::fs::create_dir_all(to.parent().unwrap_or(&self.out)).map_err(|e| format!("{}: {e}", to.display()))?;
        std::fs::rename(&dir, &to).map_err(|e| format!("{} -> {}: {e}", dir.display(), to.display()))?;
        r.dir = to;
        if let Some(q) = self.points.iter_mut().find(|q| q.index == index) {
            q.attempts.push(r);
        }
        Ok(())
    }

    /// Every point's result, in order.
    pub fn results(&self) -> Vec<PointResult> {
        self.points.iter().map(|p| self.result(p)).collect()
    }

    /// The parameters' numeric values at a point (`None` for a value that is not a number).
    pub fn parameter_values(&self, p: &PointSpec) -> Vec<(String, Option<f64>)> {
        self.design
            .parameters
            .iter()
            .map(|t| {
                let v = p.settings.iter().find_map(|s| s.strip_prefix(t.as_str())?.strip_prefix('=')).and_then(|v| v.trim().parse().ok());
                (t.clone(), v)
            })
            .collect()
    }

    /// Write `OUT/sweep.json` from the point folders: the study's settings,
    /// every point's result, how many failed, `comparison` (the file, or
    /// null), `interrupted_by` (a signal to a local sweep) and the Slurm job
    /// that aggregated (`SLURM_JOB_ID`, null outside Slurm). Returns the
    /// number of points that did not succeed.
    pub fn write_sweep_json(&self, results: &[PointResult], comparison: serde_json::Value, interrupted_by: Option<String>) -> Result<usize, String> {
        let failed = results.iter().filter(|r| r.state != "ok").count();
        let doc = serde_json::json!({
            "scenario": self.scenario.display().to_string(),
            "set": self.set,
            "stop": self.stop,
            "design": self.design,
            "backend": self.backend,
            "points": results,
            "failed": failed,
            "comparison": comparison,
            "interrupted_by": interrupted_by,
            "aggregated_by_slurm_job": std::env::var("SLURM_JOB_ID").ok(),
        });
        write_atomic(&self.out.join(SWEEP_JSON), &serde_json::to_string_pretty(&doc).unwrap_or_default())?;
        Ok(failed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study(out: &Path) -> Study {
        Study {
            format: 1,
            scenario: "/s.toml".into(),
            scenario_sha256: String::new(),
            cosim: "/bin/cosim".into(),
            out: out.to_path_buf(),
            set: vec!["m1.c=1".into()],
            stop: Some(2.0),
            isolate_all: false,
            design: DesignSpec { vary: vec!["m1.k=1,2".into()], samples: None, sampling: Sampling::Lhs, seed: 0, parameters: vec!["m1.k".into()] },
            best: None,
            backend: Backend::Local,
            slurm: SlurmOptions::default(),
            submissions: Vec::new(),
            local_pid: None,
            points: vec![PointSpec { index: 0, label: "m1.k=1".into(), settings: vec!["m1.k=1".into()], attempts: Vec::new() }],
        }
    }

    #[test]
    fn a_point_state_comes_from_its_folder_and_an_attempt_is_kept() {
        let d = tempfile::tempdir().unwrap();
        let mut s = study(d.path());
        s.write().unwrap();
        assert_eq!(Study::read(d.path()).unwrap(), s);
        let p = s.points[0].clone();
        assert_eq!(s.result(&p).state, "not run");
        assert_eq!(s.run_args(&p).iter().map(|a| a.to_string_lossy().into_owned()).collect::<Vec<_>>().join(" "), format!("run /s.toml --out {} --set m1.c=1 --set m1.k=1 --stop 2", s.dir(&p).display()));
        assert_eq!(s.parameter_values(&p), vec![("m1.k".to_string(), Some(1.0))]);
        let dir = s.dir(&p);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("run.log"), "").unwrap();
        assert_eq!(s.result(&p).state, "failed");
        std::fs::write(dir.join("summary.json"), r#"{"status": "failed", "failure": {"message": "boom"}}"#).unwrap();
        std::fs::write(dir.join(EXIT_CODE), "1\n").unwrap();
        let r = s.result(&p);
        assert_eq!((r.state.as_str(), r.exit_code, r.error.as_deref()), ("failed", 1, Some("boom")));
        assert!(!s.succeeded(&p));
        s.archive_attempt(0).unwrap();
        assert!(!dir.exists() && d.path().join("attempts/m1.k=1/1/summary.json").exists());
        assert_eq!(s.points[0].attempts[0].error.as_deref(), Some("boom"));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("summary.json"), r#"{"status": "completed"}"#).unwrap();
        std::fs::write(dir.join(EXIT_CODE), "0\n").unwrap();
        assert!(s.succeeded(&s.points[0]));
        assert_eq!(s.result(&s.points[0]).attempts.len(), 1);
    }

    #[test]
    fn a_submitted_point_without_a_result_off_the_queue_is_failed() {
        let d = tempfile::tempdir().unwrap();
        let mut s = study(d.path());
        s.backend = Backend::Slurm;
        s.write_points().unwrap();
        let p = s.points[0].clone();
        let sub = |state: &str| Submission { indices: vec![0], array_job: Some("7".into()), aggregate_job: Some("8".into()), state: state.into(), message: None };
        // Refused: it never reached the queue.
        s.submissions.push(sub("refused"));
        assert_eq!(s.result_off_queue(&p).state, "not run");
        s.submissions.push(sub("submitted"));
        let r = s.result_off_queue(&p);
        assert_eq!((r.state.as_str(), r.exit_code), ("failed", -1));
        assert!(r.error.unwrap().ends_with("it never started (cancelled, or its node failed)"));
        std::fs::write(s.dir(&p).join("run.log"), "").unwrap();
        assert!(s.result_off_queue(&p).error.unwrap().contains("the run was killed"));
        std::fs::write(s.dir(&p).join(EXIT_CODE), "143\n").unwrap();
        assert_eq!(s.result_off_queue(&p).state, "interrupted");
        // A folder deleted to be rerun, or the local backend: as the folder says.
        std::fs::remove_dir_all(s.dir(&p)).unwrap();
        assert_eq!(s.result_off_queue(&p).state, "not run");
        s.backend = Backend::Local;
        std::fs::create_dir_all(s.dir(&p)).unwrap();
        std::fs::write(s.dir(&p).join("point.json"), "{}").unwrap();
        assert_eq!(s.result_off_queue(&p).state, "not run");
    }
}
