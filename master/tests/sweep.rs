//! `cosim sweep` on the local backend: sampled designs, the manifest,
//! `--resume`, `status`, and the bad input of the Slurm backend that needs no
//! cluster (no `sbatch`, an `sbatch` that refuses). The real cluster: `tests/slurm.rs`.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

fn osc(dir: &Path) -> String {
    write(dir, "osc.toml", &oscillator(0.5, "step = 0.01", "", "", ""))
}

/// `cosim` with `PATH` replaced (for the sbatch checks).
fn cli_path(args: &[&str], path: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cosim")).args(args).env("PATH", path).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn point_dirs(sweep: &serde_json::Value) -> Vec<PathBuf> {
    sweep["points"].as_array().unwrap().iter().map(|p| PathBuf::from(p["dir"].as_str().unwrap())).collect()
}

/// A Latin hypercube over two ranges: 4 points, one in each quarter of each
/// range, the same design for the same seed, recorded in study.json and
/// sweep.json; a Sobol design of 4 points likewise.
#[test]
fn sampled_designs_put_one_point_in_each_stratum_and_are_reproducible() {
    let d = tempfile::tempdir().unwrap();
    let s = osc(d.path());
    let run = |out: &str, design: &str, seed: &str| {
        let out = d.path().join(out);
        let (c, _, err) = cli(&["sweep", &s, "--vary", "m1.k=1:2", "--vary", "m2.k=0.5:1", "--samples", "4", "--design", design, "--seed", seed, "--jobs", "2", "--out", out.to_str().unwrap()]);
        assert_eq!(c, 0, "{err}");
        (json(&out.join("study.json")), json(&out.join("sweep.json")))
    };
    let (study, sweep) = run("lhs", "lhs", "5");
    assert_eq!(sweep["failed"], 0);
    assert_eq!(sweep["design"]["parameters"], serde_json::json!(["m1.k", "m2.k"]));
    let values = |study: &serde_json::Value, k: usize| -> Vec<f64> {
        study["points"].as_array().unwrap().iter().map(|p| p["settings"][k].as_str().unwrap().split_once('=').unwrap().1.parse().unwrap()).collect()
    };
    for (k, (lo, hi)) in [(0, (1.0, 2.0)), (1, (0.5, 1.0))] {
        let mut strata: Vec<usize> = values(&study, k).iter().map(|v| ((v - lo) / (hi - lo) * 4.0).floor() as usize).collect();
        strata.sort_unstable();
        assert_eq!(strata, [0, 1, 2, 3], "range {k}: {study}");
    }
    for p in point_dirs(&sweep) {
        assert!(p.join("results.csv").exists() && p.join("point.json").exists() && p.join("exit_code").exists(), "{}", p.display());
    }
    let (again, _) = run("lhs2", "lhs", "5");
    assert_eq!(values(&again, 0), values(&study, 0));
    let (other, _) = run("lhs3", "lhs", "6");
    assert_ne!(values(&other, 0), values(&study, 0));
    let (sobol, sweep) = run("sobol", "sobol", "5");
    assert_eq!(sweep["design"]["sampling"], "sobol");
    let mut q: Vec<usize> = values(&sobol, 0).iter().map(|v| ((v - 1.0) * 4.0).floor() as usize).collect();
    q.sort_unstable();
    assert_eq!(q, [0, 1, 2, 3], "a scrambled Sobol set of 4 points is stratified too");
}

/// A study with a failing point (exit 1): sweep.json keeps its failure and
/// partial results; `status` says done / failed; `--resume` reruns only the
/// failed point and a point whose results were deleted, keeping the earlier
/// attempt under OUT/attempts/ and in sweep.json.
#[test]
fn resume_reruns_only_points_without_a_successful_summary_and_keeps_failures() {
    let d = tempfile::tempdir().unwrap();
    let scenario = format!(
        "[simulation]\nstop_time = 0.5\n\n[algorithm]\nstep = 0.01\n\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n[unit.parameters]\nerror_time = 10.0\n\n[output]\ninterval = 0.01\n",
        fmu("test_faulty")
    );
    let s = write(d.path(), "f.toml", &scenario);
    let out = d.path().join("study");
    let o = out.to_str().unwrap();
    let (c, _, err) = cli(&["sweep", &s, "--vary", "f.error_time=0.2,10,20", "--out", o, "--jobs", "1"]);
    assert_eq!(c, 1, "{err}");
    let sweep = json(&out.join("sweep.json"));
    let states: Vec<&str> = sweep["points"].as_array().unwrap().iter().map(|p| p["state"].as_str().unwrap()).collect();
    assert_eq!(states, ["failed", "ok", "ok"], "{sweep}");
    assert_eq!(sweep["failed"], 1);
    assert!(sweep["points"][0]["error"].as_str().unwrap().contains("deliberate"), "{sweep}");
    let failed_dir = PathBuf::from(sweep["points"][0]["dir"].as_str().unwrap());
    assert!(failed_dir.join("results.csv").exists(), "a failed point keeps its partial results");

    let (c, status, _) = cli(&["sweep", "status", o]);
    assert_eq!(c, 0);
    assert!(status.contains("3 points: 2 done, 1 failed"), "{status}");
    assert!(status.lines().any(|l| l.starts_with("failed") && l.contains("f.error_time=0.2") && l.contains("exit code 1")), "{status}");

    // Delete the results of a successful point; the other keeps its files untouched.
    let dirs = point_dirs(&sweep);
    std::fs::remove_file(dirs[1].join("summary.json")).unwrap();
    let kept = dirs[2].join("results.csv");
    let before = std::fs::metadata(&kept).unwrap().modified().unwrap();
    let (c, _, err) = cli(&["sweep", "--resume", o]);
    assert_eq!(c, 1, "the failed point fails again: {err}");
    assert!(err.contains("2 of 3 points to rerun"), "{err}");
    assert_eq!(std::fs::metadata(&kept).unwrap().modified().unwrap(), before, "a successful point was rerun");
    let sweep = json(&out.join("sweep.json"));
    let p0 = &sweep["points"][0];
    assert_eq!((p0["state"].as_str(), p0["attempts"][0]["state"].as_str()), (Some("failed"), Some("failed")), "{sweep}");
    assert!(PathBuf::from(p0["attempts"][0]["dir"].as_str().unwrap()).join("results.csv").exists(), "the earlier attempt's results are kept");
    assert_eq!(sweep["points"][1]["state"], "ok");
    assert_eq!(sweep["points"][1]["attempts"][0]["state"], "ok", "summary deleted, exit code 0 kept: {sweep}");
    assert!(sweep["points"][2].get("attempts").is_none());
    assert!(out.join("attempts/f.error_time=10/1/results.csv").exists());

    // Resuming with nothing to do but the failure reruns the failure alone.
    let (c, _, err) = cli(&["sweep", "--resume", o]);
    assert_eq!(c, 1);
    assert!(err.contains("1 of 3 points to rerun"), "{err}");
    assert_eq!(json(&out.join("sweep.json"))["points"][0]["attempts"].as_array().unwrap().len(), 2);
}

/// Bad input is exit 2 before anything runs or is submitted.
#[test]
fn bad_designs_and_a_missing_or_refusing_sbatch_exit_2() {
    let d = tempfile::tempdir().unwrap();
    let s = osc(d.path());
    let out = d.path().join("o");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--vary", "m1.k=2:1", "--samples", "4"], "is empty (lo must be below hi)"),
        (vec!["--vary", "m1.k=1:2", "--samples", "0"], "--samples 0"),
        (vec!["--vary", "m1.k=1:2"], "needs --samples"),
        (vec!["--vary", "m1.k=1,2", "--samples", "3"], "needs at least one range"),
        (vec!["--vary", "m1.k=1:2", "--samples", "3", "--design", "grid"], "expected lhs or sobol"),
        (vec!["--vary", "m1.k=1,2", "--backend", "pbs"], "expected local or slurm"),
        (vec!["--vary", "m1.k=1,2", "--best", "max:"], "no response named"),
    ] {
        let mut a = vec!["sweep", s.as_str(), "--out", o];
        a.extend(args);
        let (c, _, err) = cli(&a);
        assert_eq!(c, 2, "{a:?}: {err}");
        assert!(err.contains(needle), "{a:?}: {err}");
    }
    assert!(!out.exists(), "bad input wrote a study");

    // No sbatch on the PATH: said before anything is written.
    let empty = d.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let (c, _, err) = cli_path(&["sweep", &s, "--vary", "m1.k=1,2", "--backend", "slurm", "--out", o], &empty);
    assert_eq!(c, 2, "{err}");
    assert!(err.contains("`sbatch` is not on the PATH"), "{err}");
    assert!(!out.exists());

    // An sbatch that refuses: its own message, exit 2, and the manifest says so.
    let fake = d.path().join("fake");
    std::fs::create_dir_all(&fake).unwrap();
    let sb = fake.join("sbatch");
    std::fs::write(&sb, "#!/bin/sh\necho 'sbatch: error: invalid partition specified: nope' >&2\necho 'sbatch: error: Batch job submission failed: Invalid partition name specified' >&2\nexit 1\n").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&sb, std::fs::Permissions::from_mode(0o755)).unwrap();
    let (c, _, err) = cli_path(&["sweep", &s, "--vary", "m1.k=1,2", "--backend", "slurm", "--partition", "nope", "--out", o], &fake);
    assert_eq!(c, 2, "{err}");
    assert!(err.contains("Invalid partition name specified"), "{err}");
    let study = json(&out.join("study.json"));
    assert_eq!(study["submissions"][0]["state"], "refused", "{study}");
    assert!(study["submissions"][0]["message"].as_str().unwrap().contains("invalid partition"));
    assert!(study["submissions"][0]["array_job"].is_null());
    let (c, status, _) = cli(&["sweep", "status", o]);
    assert_eq!(c, 0);
    assert!(status.contains("2 points: 2 not run") && status.contains("refused"), "{status}");
}

/// The `[sweep.slurm]` table and the command line's options reach `sbatch`
/// (the command line wins), `--jobs` caps the array, the aggregation job
/// depends on the array with `afterany`; a run ignores the table, and a
/// key it does not know is refused at its line.
#[test]
fn slurm_options_from_the_scenario_table_and_the_command_line_reach_sbatch() {
    let d = tempfile::tempdir().unwrap();
    let table = "\n[sweep.slurm]\npartition = \"short\"\ntime = \"00:30:00\"\ncpus_per_task = 1\nmem = \"2G\"\noptions = [\"--account=eng\"]\n";
    let s = write(d.path(), "s.toml", &(oscillator(0.1, "step = 0.01", "", "", "") + table));
    let fake = d.path().join("fake");
    std::fs::create_dir_all(&fake).unwrap();
    let log = d.path().join("args");
    let sb = fake.join("sbatch");
    std::fs::write(&sb, format!("#!/bin/sh\necho \"$@\" >> '{}'\necho 42\n", log.display())).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&sb, std::fs::Permissions::from_mode(0o755)).unwrap();
    let out = d.path().join("o");
    let (c, _, err) = cli_path(&["sweep", &s, "--vary", "m1.k=1,2,3", "--backend", "slurm", "--time", "5", "--jobs", "2", "--sbatch-option=--qos=low", "--out", out.to_str().unwrap()], &fake);
    assert_eq!(c, 0, "{err}");
    let calls = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = calls.lines().collect();
    assert_eq!(lines.len(), 2, "{calls}");
    let o = out.display();
    assert_eq!(lines[0], format!("--parsable --job-name=cosim-sweep --array=0-2%2 --output={o}/slurm/%A_%a.out --partition=short --time=5 --cpus-per-task=1 --mem=2G --account=eng --qos=low {o}/slurm/point.sh"));
    assert_eq!(lines[1], format!("--parsable --job-name=cosim-sweep-aggregate --dependency=afterany:42 --output={o}/slurm/aggregate-%j.out --partition=short --time=5 --account=eng --qos=low {o}/slurm/aggregate.sh"));
    let script = std::fs::read_to_string(out.join("slurm/point.sh")).unwrap();
    assert!(script.contains("sweep point") && script.contains("\"$SLURM_ARRAY_TASK_ID\""), "{script}");
    let (c, _, err) = cli(&["run", &s, "--out", d.path().join("run").to_str().unwrap()]);
    assert_eq!(c, 0, "a run ignores [sweep.slurm]: {err}");
    let bad = write(d.path(), "bad.toml", &(oscillator(0.1, "step = 0.01", "", "", "") + "\n[sweep.slurm]\nqueue = \"x\"\n"));
    let (c, _, err) = cli(&["run", &bad]);
    assert_eq!(c, 2);
    assert!(err.contains("unknown field `queue`"), "{err}");
}
