//! The Slurm backend: a study's points as one job array (`sbatch --array`,
//! task id = point index, each task `cosim sweep point OUT INDEX`) and an
//! aggregation job (`cosim sweep aggregate OUT`) that waits for the whole
//! array (`--dependency=afterany`), so `sweep.json` and the comparison are
//! written however the points ended. The scripts go to `OUT/slurm/`, and so
//! does Slurm's output of each task (`%A_%a.out`) and of the aggregation.
//!
//! Every submission is recorded in the manifest before and after `sbatch`
//! runs; when the aggregation job is refused, the array is cancelled and the
//! manifest says so. Queries: `squeue` for pending and running tasks; the
//! rest is read from the point folders.

use super::study::{Study, PointSpec};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// `sbatch` options of a study: the `[sweep.slurm]` table of the scenario,
/// then the command line's (which win; `options` are appended).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmOptions {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time`, Slurm's time format (`MM`, `HH:MM:SS`, `D-HH`...).
    pub time: Option<String>,
    /// `--cpus-per-task`.
    pub cpus_per_task: Option<u32>,
    /// `--mem`, e.g. `2G`.
    pub mem: Option<String>,
    /// At most this many tasks at once (the array's `%N`).
    pub max_parallel: Option<usize>,
    /// Further `sbatch` options, each one argument (`--account=eng`).
    #[serde(default)]
    pub options: Vec<String>,
}

impl SlurmOptions {
    /// These options with `over`'s given ones in their place (and its `options` appended).
    pub fn merged(&self, over: &SlurmOptions) -> SlurmOptions {
        SlurmOptions {
            partition: over.partition.clone().or_else(|| self.partition.clone()),
            time: over.time.clone().or_else(|| self.time.clone()),
            cpus_per_task: over.cpus_per_task.or(self.cpus_per_task),
            mem: over.mem.clone().or_else(|| self.mem.clone()),
            max_parallel: over.max_parallel.or(self.max_parallel),
            options: self.options.iter().chain(&over.options).cloned().collect(),
        }
    }

    /// The options common to both jobs.
    fn args(&self, with_resources: bool) -> Vec<String> {
        let mut a = Vec::new();
        if let Some(p) = &self.partition {
            a.push(format!("--partition={p}"));
        }
        if let Some(t) = &self.time {
            a.push(format!("--time={t}"));
        }
        if with_resources {
            if let Some(c) = self.cpus_per_task {
                a.push(format!("--cpus-per-task={c}"));
            }
            if let Some(m) = &self.mem {
                a.push(format!("--mem={m}"));
            }
        }
        a.extend(self.options.iter().cloned());
        a
    }
}

/// One submission of (some of) a study's points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    /// The point indices submitted.
    pub indices: Vec<usize>,
    /// The array job's id, once `sbatch` gave it.
    pub array_job: Option<String>,
    /// The aggregation job's id.
    pub aggregate_job: Option<String>,
    /// `submitting`, `submitted`, `refused` or `cancelled`.
    pub state: String,
    /// The scheduler's message when refused.
    pub message: Option<String>,
}

/// An executable `name` on the PATH.
pub fn find_on_path(name: &str) -> Option<PathBuf> {
    use std::os::unix::fs::PermissionsExt;
    std::env::split_paths(&std::env::var_os("PATH")?)
        .map(|d| d.join(name))
        .find(|p| p.metadata().is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0))
}

/// The array's index list, runs compressed: `0-3,5,7-8`.
pub fn array_spec(indices: &[usize]) -> String {
    let mut v = indices.to_vec();
    v.sort_unstable();
    v.dedup();
    let mut parts = Vec::new();
    let mut k = 0;
    while k < v.len() {
        let mut j = k;
        while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
            j += 1;
        }
        parts.push(if j == k { v[k].to_string() } else { format!("{}-{}", v[k], v[j]) });
        k = j + 1;
    }
    parts.join(",")
}

/// `s` single-quoted for sh.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn write_script(path: &Path, comment: &str, command: &str) -> Result<(), String> {
    let text = format!("#!/bin/sh\n# {comment} (written by cosim sweep; the study is study.json beside this folder)\n{command}\n");
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Run a scheduler command; its stdout, or its own message.
fn run(program: &Path, args: &[String]) -> Result<String, String> {
    let out = Command::new(program).args(args).output().map_err(|e| format!("{}: {e}", program.display()))?;
    if out.status.success() {
        return Ok(String::from_utf8_lossy(&out.stdout).into_owned());
    }
    let err = String::from_utf8_lossy(&out.stderr).trim().to_string();
    let msg = if err.is_empty() { String::from_utf8_lossy(&out.stdout).trim().to_string() } else { err };
    Err(format!("{} failed ({}): {msg}", program.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(), out.status))
}

/// The job id of `sbatch --parsable` (`ID` or `ID;CLUSTER`).
fn job_id(stdout: &str) -> String {
    stdout.trim().split(';').next().unwrap_or_default().to_string()
}

/// `sbatch` from the PATH, or why not.
pub fn sbatch() -> Result<PathBuf, String> {
    find_on_path("sbatch").ok_or_else(|| "--backend slurm: `sbatch` is not on the PATH (run the study where Slurm's commands are, e.g. a login node, or use --backend local)".to_string())
}

/// Submit the points `indices` of `study` (whose manifest must already be
/// written): the array, then the aggregation job after it. The manifest
/// records the submission at each step. Err: the scheduler's message (the
/// array is cancelled if the aggregation job is refused).
pub fn submit(study: &mut Study, indices: &[usize]) -> Result<Submission, String> {
    let sbatch = sbatch()?;
    let dir = study.out.join("slurm");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let (cosim, out) = (quote(&study.cosim.display().to_string()), quote(&study.out.display().to_string()));
    let task = dir.join("point.sh");
    let agg = dir.join("aggregate.sh");
    write_script(&task, "one point of the study per array task", &format!("exec {cosim} sweep point {out} \"$SLURM_ARRAY_TASK_ID\""))?;
    write_script(&agg, "the aggregation: sweep.json and the comparison", &format!("exec {cosim} sweep aggregate {out}"))?;
    study.submissions.push(Submission { indices: indices.to_vec(), array_job: None, aggregate_job: None, state: "submitting".into(), message: None });
    study.write()?;
    let k = study.submissions.len() - 1;
    let mut array = array_spec(indices);
    if let Some(n) = study.slurm.max_parallel {
        array.push_str(&format!("%{n}"));
    }
    let mut args = vec!["--parsable".to_string(), "--job-name=cosim-sweep".into(), format!("--array={array}"), format!("--output={}", dir.join("%A_%a.out").display())];
    args.extend(study.slurm.args(true));
    args.push(task.display().to_string());
    let refuse = |study: &mut Study, state: &str, msg: &str| -> String {
        study.submissions[k].state = state.into();
        study.submissions[k].message = Some(msg.to_string());
        let _ = study.write();
        msg.to_string()
    };
    let array_job = match run(&sbatch, &args) {
        Ok(o) => job_id(&o),
        Err(e) => return Err(refuse(study, "refused", &e)),
    };
    study.submissions[k].array_job = Some(array_job.clone());
    study.write()?;
    let mut args = vec!["--parsable".to_string(), "--job-name=cosim-sweep-aggregate".into(), format!("--dependency=afterany:{array_job}"), format!("--output={}", dir.join("aggregate-%j.out").display())];
    args.extend(study.slurm.args(false));
    args.push(agg.display().to_string());
    match run(&sbatch, &args) {
        Ok(o) => study.submissions[k].aggregate_job = Some(job_id(&o)),
        Err(e) => {
            let cancelled = find_on_path("scancel").map(|s| run(&s, std::slice::from_ref(&array_job)));
            let note = match cancelled {
                Some(Ok(_)) => format!("the aggregation job was refused, so the array job {array_job} was cancelled: {e}"),
                _ => format!("the aggregation job was refused, and the array job {array_job} could not be cancelled (scancel it): {e}"),
            };
            return Err(refuse(study, "cancelled", &note));
        }
    }
    study.submissions[k].state = "submitted".into();
    study.write()?;
    Ok(study.submissions[k].clone())
}

/// What `squeue` says about a study's jobs.
#[derive(Clone, Debug, Default)]
pub struct Queue {
    /// Point index -> Slurm state (`PENDING`, `RUNNING`, ...) of its array task.
    pub tasks: HashMap<usize, String>,
    /// The aggregation jobs in the queue, with their state.
    pub aggregation: Vec<(String, String)>,
}

impl Queue {
    /// Whether any job of the study is in the queue.
    pub fn busy(&self) -> bool {
        !self.tasks.is_empty() || !self.aggregation.is_empty()
    }
}

/// The study's jobs in `squeue` (array tasks one per line).
pub fn queue(study: &Study) -> Result<Queue, String> {
    let squeue = find_on_path("squeue").ok_or("`squeue` is not on the PATH")?;
    let text = run(&squeue, &["--noheader".into(), "--array".into(), "--format=%F|%K|%i|%T".into()])?;
    let arrays: Vec<&str> = study.submissions.iter().filter_map(|s| s.array_job.as_deref()).collect();
    let aggs: Vec<&str> = study.submissions.iter().filter_map(|s| s.aggregate_job.as_deref()).collect();
    let mut q = Queue::default();
    for line in text.lines() {
        let f: Vec<&str> = line.trim().split('|').collect();
        let [array, task, id, state] = f[..] else { continue };
        if arrays.contains(&array) {
            if let Ok(i) = task.parse() {
                q.tasks.insert(i, state.to_string());
            }
        } else if aggs.contains(&id) {
            q.aggregation.push((id.to_string(), state.to_string()));
        }
    }
    Ok(q)
}

/// A point's state for `cosim sweep status`: `done`, `running`, `pending`,
/// `failed`, `interrupted` or `not run`. `queue` is what the scheduler says
/// (Slurm; `None` when it could not be asked), `local_running` whether the
/// local sweep that runs the study is alive. A submitted task that is not in
/// the queue and left no result is `failed` ([`Study::result_off_queue`]).
pub fn point_status(study: &Study, p: &PointSpec, queue: Option<&Queue>, local_running: bool) -> String {
    if study.succeeded(p) {
        return "done".into();
    }
    if let Some(s) = queue.and_then(|q| q.tasks.get(&p.index)) {
        return match s.as_str() {
            "PENDING" | "REQUEUED" | "SUSPENDED" => "pending".into(),
            _ => "running".into(),
        };
    }
    let dir = study.dir(p);
    let exited = dir.join(super::study::EXIT_CODE).exists();
    if local_running && !exited {
        return if dir.join("run.log").exists() { "running".into() } else { "pending".into() };
    }
    // The scheduler answered and does not list the task: it has left the queue.
    let r = if queue.is_some() { study.result_off_queue(p) } else { study.result(p) };
    match r.state.as_str() {
        "ok" => "done".into(),
        s => s.into(),
    }
}

/// Block until none of the study's jobs is in the queue, printing a line of
/// progress whenever the counts change (`every`: between looks).
pub fn wait(study: &Study, every: std::time::Duration) -> Result<(), String> {
    let mut last = String::new();
    let mut errors = 0;
    loop {
        let q = match queue(study) {
            Ok(q) => {
                errors = 0;
                q
            }
            // A busy controller may time out now and then: give up after a minute of failures.
            Err(e) if errors * every.as_secs_f64().max(0.5) as u32 > 60 => return Err(e),
            Err(_) => {
                errors += 1;
                std::thread::sleep(every);
                continue;
            }
        };
        let line = progress(study, Some(&q));
        let agg = if q.aggregation.is_empty() { String::new() } else { ", aggregation queued".into() };
        if line != last {
            eprintln!("sweep: {line}{agg}");
            last = line;
        }
        if !q.busy() {
            return Ok(());
        }
        std::thread::sleep(every);
    }
}

/// `N points: a done, b running, ...` (only the states that occur).
pub fn progress(study: &Study, queue: Option<&Queue>) -> String {
    let states: Vec<String> = study.points.iter().map(|p| point_status(study, p, queue, false)).collect();
    counts(&states)
}

/// `N points: a done, b running, ...` of a list of states.
pub fn counts(states: &[String]) -> String {
    let mut parts = Vec::new();
    for s in ["done", "running", "pending", "failed", "interrupted", "not run"] {
        let n = states.iter().filter(|x| x.as_str() == s).count();
        if n > 0 {
            parts.push(format!("{n} {s}"));
        }
    }
    format!("{} points: {}", states.len(), parts.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_specs_compress_runs_and_options_merge() {
        assert_eq!(array_spec(&[0, 1, 2, 3, 5, 8, 7]), "0-3,5,7-8");
        assert_eq!(array_spec(&[4]), "4");
        assert_eq!(quote("/a b/it's"), r"'/a b/it'\''s'");
        assert_eq!(job_id("123;cluster\n"), "123");
        let table = SlurmOptions { partition: Some("short".into()), time: Some("10".into()), options: vec!["--account=a".into()], ..Default::default() };
        let cli = SlurmOptions { time: Some("1:00:00".into()), mem: Some("2G".into()), options: vec!["--qos=b".into()], ..Default::default() };
        let m = table.merged(&cli);
        assert_eq!(m.args(true), ["--partition=short", "--time=1:00:00", "--mem=2G", "--account=a", "--qos=b"]);
        assert_eq!(m.args(false), ["--partition=short", "--time=1:00:00", "--account=a", "--qos=b"]);
        assert_eq!(counts(&["done".into(), "failed".into(), "done".into()]), "3 points: 2 done, 1 failed");
    }
}
