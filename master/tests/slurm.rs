//! `cosim sweep --backend slurm` (and `cosim.sweep(backend="slurm")` from the
//! Python package) against a real Slurm: a single-node cluster
//! started here (munged, slurmctld, slurmd on this machine, configuration and
//! state in a temporary folder, stopped again by their process ids).
//!
//! Without Slurm's programs the tests are reported as ignored, loudly; with
//! `COSIM_REQUIRE_SLURM=1` (as `.ci/run` sets) they fail instead. A harness of
//! our own (libtest-mimic), so that the cluster starts once for all tests and
//! a missing Slurm shows as `ignored`, never as a pass.

mod common;
use common::*;
use libtest_mimic::{Arguments, Failed, Trial};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const PROGRAMS: [&str; 8] = ["munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "scontrol", "scancel"];

/// Where a program is: the PATH, then the sbin folders (daemons live there).
fn program(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path).chain(["/usr/sbin", "/sbin", "/usr/bin"].map(PathBuf::from)).map(|d| d.join(name)).find(|p| p.is_file())
}

/// The running test cluster.
struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
    daemons: std::sync::Mutex<Vec<(&'static str, Child)>>,
}

impl Cluster {
    /// A command of Slurm (or cosim) that talks to this cluster.
    fn cmd(&self, program_path: &Path) -> Command {
        let mut c = Command::new(program_path);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    fn slurm(&self, name: &str, args: &[&str]) -> String {
        let out = self.cmd(&program(name).unwrap()).args(args).output().unwrap();
        assert!(out.status.success(), "{name} {args:?}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn logs(&self) -> String {
        let mut s = String::new();
        for f in ["slurmctld.log", "slurmd.log", "munged.log"] {
            let t = std::fs::read_to_string(self.dir.path().join(f)).unwrap_or_default();
            let tail: Vec<&str> = t.lines().rev().take(15).collect();
            s.push_str(&format!("--- {f} (last lines)\n{}\n", tail.into_iter().rev().collect::<Vec<_>>().join("\n")));
        }
        s
    }

    fn start() -> Result<Cluster, String> {
        let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
        let d = dir.path();
        let host = String::from_utf8_lossy(&Command::new("hostname").arg("-s").output().map_err(|e| e.to_string())?.stdout).trim().to_string();
        let cpus = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
        let port = || std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).map_err(|e| e.to_string());
        let (p1, p2) = (port()?, port()?);
        for sub in ["state", "spool", "munge"] {
            std::fs::create_dir_all(d.join(sub)).map_err(|e| e.to_string())?;
        }
        let key: Vec<u8> = (0..1024u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8 ^ (std::process::id() as u8)).collect();
        let keyfile = d.join("munge/munge.key");
        std::fs::write(&keyfile, key).map_err(|e| e.to_string())?;
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&keyfile, std::fs::Permissions::from_mode(0o600)).map_err(|e| e.to_string())?;
        let sock = d.join("munge/munge.sock");
        let select = if Command::new(program("slurmctld").unwrap()).arg("-V").output().is_ok_and(|o| {
            let v = String::from_utf8_lossy(&o.stdout).to_string();
            // cons_tres since Slurm 19.05; linear before.
            v.split_whitespace().nth(1).and_then(|x| x.split('.').next()?.parse::<u32>().ok()).is_some_and(|major| major >= 19)
        }) {
            "select/cons_tres\nSelectTypeParameters=CR_CPU"
        } else {
            "select/linear"
        };
        let conf = d.join("slurm.conf");
        let text = format!(
            "ClusterName=cosimtest\nSlurmctldHost={host}(127.0.0.1)\nSlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\nAuthInfo=socket={sock}\nCredType=cred/munge\n\
             SlurmctldPort={p1}\nSlurmdPort={p2}\nStateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\nSlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSelectType={select}\n\
             SchedulerType=sched/backfill\nJobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\nMpiDefault=none\nReturnToService=2\nMinJobAge=600\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\nPartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
            sock = sock.display(),
            d = d.display()
        );
        std::fs::write(&conf, text).map_err(|e| e.to_string())?;
        let c = Cluster { dir, conf, daemons: std::sync::Mutex::new(Vec::new()) };
        let d = c.dir.path().to_path_buf();
        let spawn = |name: &str, args: Vec<String>, c: &Cluster| -> Result<Child, String> {
            c.cmd(&program(name).unwrap()).args(args).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null()).spawn().map_err(|e| format!("{name}: {e}"))
        };
        let m = |p: &str| d.join(p).display().to_string();
        // Root runs the daemons here: munged needs --force for that.
        let munged = spawn("munged", vec!["--foreground".into(), "--force".into(), format!("--key-file={}", m("munge/munge.key")), format!("--socket={}", sock.display()), format!("--pid-file={}", m("munge/munged.pid")), format!("--log-file={}", m("munged.log")), format!("--seed-file={}", m("munge/seed"))], &c)?;
        c.daemons.lock().unwrap().push(("munged", munged));
        let t0 = Instant::now();
        while !sock.exists() {
            if t0.elapsed() > Duration::from_secs(20) {
                let logs = c.logs();
                c.stop();
                return Err(format!("munged made no socket in 20 s\n{logs}"));
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let ctld = spawn("slurmctld", vec!["-D".into(), "-i".into(), "-f".into(), c.conf.display().to_string()], &c)?;
        c.daemons.lock().unwrap().push(("slurmctld", ctld));
        let slurmd = spawn("slurmd", vec!["-D".into(), "-f".into(), c.conf.display().to_string()], &c)?;
        c.daemons.lock().unwrap().push(("slurmd", slurmd));
        let t0 = Instant::now();
        loop {
            let out = c.cmd(&program("sinfo").unwrap()).args(["-h", "-N", "-o", "%T"]).output();
            if out.is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle") {
                return Ok(c);
            }
            let ended = c.daemons.lock().unwrap().iter_mut().find_map(|(name, child)| Some((*name, child.try_wait().ok().flatten()?)));
            if let Some((name, st)) = ended {
                let logs = c.logs();
                c.stop();
                return Err(format!("{name} ended ({st}) before the node was idle\n{logs}"));
            }
            if t0.elapsed() > Duration::from_secs(60) {
                let logs = c.logs();
                c.stop();
                return Err(format!("the node is not idle after 60 s\n{logs}"));
            }
            std::thread::sleep(Duration::from_millis(300));
        }
    }

    /// Stop the daemons by their process ids: SIGTERM, then SIGKILL after 10 s.
    fn stop(&self) {
        use nix::sys::signal::{kill, Signal};
        use nix::unistd::Pid;
        let mut daemons = self.daemons.lock().unwrap_or_else(|p| p.into_inner());
        for (_, child) in daemons.iter_mut().rev() {
            let pid = Pid::from_raw(child.id() as i32);
            let _ = kill(pid, Signal::SIGTERM);
            let t0 = Instant::now();
            while child.try_wait().ok().flatten().is_none() {
                if t0.elapsed() > Duration::from_secs(10) {
                    let _ = child.kill();
                    let _ = child.wait();
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        daemons.clear();
    }
}

static CLUSTER: OnceLock<Result<Cluster, String>> = OnceLock::new();

fn cluster() -> Result<&'static Cluster, Failed> {
    CLUSTER.get().expect("started in main").as_ref().map_err(|e| format!("the test cluster did not start: {e}").into())
}

/// `cosim ARGS` against the cluster: (exit code, stdout, stderr).
fn cosim(c: &Cluster, args: &[&str]) -> (i32, String, String) {
    let out = c.cmd(Path::new(env!("CARGO_BIN_EXE_cosim"))).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

fn check(ok: bool, msg: impl FnOnce() -> String) -> Result<(), Failed> {
    if ok {
        Ok(())
    } else {
        Err(msg().into())
    }
}

/// A 6-point study of the test oscillator: 3 x 2 values.
const VARY: [&str; 4] = ["--vary", "m1.k=1,2,3", "--vary", "m2.k=0.5,1"];

fn scenario(dir: &Path) -> String {
    let p = dir.join("osc.toml");
    std::fs::write(&p, oscillator(0.5, "step = 0.01", "", "", "")).unwrap();
    p.display().to_string()
}

/// The points of a sweep.json by label: (exit code, state, results.csv bytes).
fn points(sweep: &serde_json::Value) -> Vec<(String, i64, String, Vec<u8>)> {
    sweep["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let dir = PathBuf::from(p["dir"].as_str().unwrap());
            (p["label"].as_str().unwrap().to_string(), p["exit_code"].as_i64().unwrap(), p["state"].as_str().unwrap().to_string(), std::fs::read(dir.join("results.csv")).unwrap_or_default())
        })
        .collect()
}

/// `--backend slurm --wait`: every point's results.csv is bit-identical to
/// the local backend's, sweep.json lists the same points, and it was written
/// by the aggregation job submitted with the array, after the array.
fn slurm_study_matches_the_local_backend_bit_for_bit() -> Result<(), Failed> {
    let c = cluster()?;
    let d = tempfile::tempdir()?;
    let s = scenario(d.path());
    let (local, remote) = (d.path().join("local"), d.path().join("slurm"));
    let mut args = vec!["sweep", s.as_str()];
    args.extend(VARY);
    let (code, _, err) = cosim(c, &[&args[..], &["--out", local.to_str().unwrap()]].concat());
    check(code == 0, || format!("local sweep: {err}"))?;
    let (code, _, err) = cosim(c, &[&args[..], &["--out", remote.to_str().unwrap(), "--backend", "slurm", "--time", "10", "--cpus-per-task", "1", "--wait"]].concat());
    check(code == 0, || format!("slurm sweep exit {code}: {err}\n{}", c.logs()))?;
    check(err.contains("6 points: 6 done"), || format!("no progress to the end: {err}"))?;
    let (a, b) = (json(&local.join("sweep.json")), json(&remote.join("sweep.json")));
    check(a["backend"] == "local" && b["backend"] == "slurm", || format!("{a}\n{b}"))?;
    let (pa, pb) = (points(&a), points(&b));
    check(pa.len() == 6 && pa.iter().all(|p| p.1 == 0 && p.2 == "ok" && !p.3.is_empty()), || format!("local points: {a}"))?;
    check(pa == pb, || format!("the points differ between backends:\n{a}\n{b}"))?;
    let study = json(&remote.join("study.json"));
    let sub = &study["submissions"][0];
    check(sub["state"] == "submitted" && sub["indices"] == serde_json::json!([0, 1, 2, 3, 4, 5]), || format!("{study}"))?;
    check(b["aggregated_by_slurm_job"] == sub["aggregate_job"] && sub["aggregate_job"] != sub["array_job"], || format!("sweep.json not by the aggregation job: {b}\n{study}"))?;
    let newest_point = pb.iter().map(|p| std::fs::metadata(remote.join(&p.0).join("summary.json")).unwrap().modified().unwrap()).max().unwrap();
    check(std::fs::metadata(remote.join("sweep.json"))?.modified()? >= newest_point, || "sweep.json is older than a point".into())?;
    for i in 0..6 {
        let log = remote.join("slurm").join(format!("{}_{i}.out", sub["array_job"].as_str().unwrap()));
        check(log.exists(), || format!("no task output {}", log.display()))?;
    }
    Ok(())
}

/// `cosim.sweep(..., backend="slurm")` from Python (the package in
/// `COSIM_PYTHON`'s interpreter, which `.ci/run` installs): the package's own
/// `cosim` command submits the job array and, with `wait`, the call returns
/// once the aggregation job has written sweep.json. Every point's results.csv
/// is bit-identical to the CLI's local sweep of the same study, and the
/// `Study` the call returns lists the same points, states and values. Without
/// the interpreter or the package the test fails, saying so.
fn slurm_sweep_from_python_matches_the_cli_bit_for_bit() -> Result<(), Failed> {
    let c = cluster()?;
    let py = std::env::var_os("COSIM_PYTHON").map(PathBuf::from).ok_or("COSIM_PYTHON is not set: the Python with the cosim package (`.ci/run` sets it and runs `pip install ./python`)")?;
    let d = tempfile::tempdir()?;
    let s = scenario(d.path());
    let (local, remote) = (d.path().join("local"), d.path().join("python"));
    let (code, _, err) = cosim(c, &["sweep", &s, "--vary", "m1.k=1,2,3", "--out", local.to_str().unwrap()]);
    check(code == 0, || format!("local sweep: {err}"))?;
    let script = r#"
import json, sys, cosim
study = cosim.sweep(sys.argv[1], vary={"m1.k": [1, 2, 3]}, out=sys.argv[2], backend="slurm", progress=False)
print(json.dumps({"exit_code": study.exit_code, "points": [[p.label, p.state, p.settings, list(p.results["m1.x1"][-1:])] for p in study.points]}))
"#;
    let out = c.cmd(&py).args(["-c", script, &s, remote.to_str().unwrap()]).output()?;
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    check(out.status.success(), || format!("python cosim.sweep(backend=\"slurm\") failed ({}):\n{stdout}\n{stderr}\n{}", out.status, c.logs()))?;
    let answer: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap_or_default()).map_err(|e| format!("not the script's JSON ({e}): {stdout}"))?;
    let (a, b) = (json(&local.join("sweep.json")), json(&remote.join("sweep.json")));
    check(b["backend"] == "slurm" && b["aggregated_by_slurm_job"].is_string(), || format!("not a Slurm study: {b}"))?;
    let (pa, pb) = (points(&a), points(&b));
    check(pa.len() == 3 && pa.iter().all(|p| p.1 == 0 && p.2 == "ok" && !p.3.is_empty()), || format!("local points: {a}"))?;
    check(pa == pb, || format!("the points differ between the CLI's local sweep and Python's Slurm sweep:\n{a}\n{b}"))?;
    // What Python got: the same labels and states, and the last recorded m1.x1
    // of each point equal to the CLI's results.csv's last row.
    check(answer["exit_code"] == 0, || format!("{answer}"))?;
    let got = answer["points"].as_array().ok_or("no points")?;
    check(got.len() == 3, || format!("{answer}"))?;
    for (g, p) in got.iter().zip(&pa) {
        let csv = String::from_utf8_lossy(&p.3);
        let header: Vec<&str> = csv.lines().next().unwrap_or_default().split(',').collect();
        let col = header.iter().position(|h| *h == "m1.x1").ok_or("no m1.x1 column")?;
        let last: f64 = csv.lines().last().unwrap_or_default().split(',').nth(col).and_then(|v| v.parse().ok()).ok_or("no last m1.x1")?;
        check(g[0] == p.0.as_str() && g[1] == "ok" && g[3][0].as_f64() == Some(last), || format!("Python's point {g} against the CLI's {} (last m1.x1 {last})", p.0))?;
    }
    Ok(())
}

/// A held submission: `status` shows every point pending and the aggregation
/// job waits on the array (`Dependency=afterany:<array>`); released, the study
/// ends; after two points' folders are deleted, `--resume` submits those
/// two alone (held again, then released), leaves the others' files untouched and gives the same
/// results again; `status` then shows all done.
fn slurm_resume_reruns_only_deleted_points_and_status_follows() -> Result<(), Failed> {
    let c = cluster()?;
    let d = tempfile::tempdir()?;
    let s = scenario(d.path());
    let out = d.path().join("study");
    let o = out.to_str().unwrap();
    let mut args = vec!["sweep", s.as_str()];
    args.extend(VARY);
    args.extend(["--out", o, "--backend", "slurm", "--sbatch-option=--hold"]);
    let (code, _, err) = cosim(c, &args);
    check(code == 0, || format!("submission: {err}"))?;
    let study = json(&out.join("study.json"));
    let (array, agg) = (study["submissions"][0]["array_job"].as_str().unwrap().to_string(), study["submissions"][0]["aggregate_job"].as_str().unwrap().to_string());
    let (_, status, _) = cosim(c, &["sweep", "status", o]);
    check(status.contains("6 points: 6 pending"), || format!("held study: {status}"))?;
    let job = c.slurm("scontrol", &["show", "job", &agg]);
    check(job.contains(&format!("Dependency=afterany:{array}")), || format!("aggregation job without the dependency: {job}"))?;
    c.slurm("scontrol", &["release", &array]);
    c.slurm("scontrol", &["release", &agg]);
    let t0 = Instant::now();
    while !out.join("sweep.json").exists() || !c.slurm("squeue", &["-h", "-j", &agg]).trim().is_empty() {
        check(t0.elapsed() < Duration::from_secs(300), || format!("the study did not end in 300 s\n{}", c.logs()))?;
        std::thread::sleep(Duration::from_millis(500));
    }
    let first = points(&json(&out.join("sweep.json")));
    check(first.iter().all(|p| p.2 == "ok"), || format!("{first:?}"))?;
    let (_, status, _) = cosim(c, &["sweep", "status", o]);
    check(status.contains("6 points: 6 done"), || status.clone())?;

    // Delete two points' results; the others must not be touched.
    for k in [1, 4] {
        std::fs::remove_dir_all(out.join(&first[k].0))?;
    }
    let stamp = |k: usize| std::fs::metadata(out.join(&first[k].0).join("results.csv")).and_then(|m| m.modified()).unwrap();
    let before: Vec<_> = [0, 2, 3, 5].map(stamp).to_vec();
    let (_, status, _) = cosim(c, &["sweep", "status", o]);
    check(status.contains("6 points: 4 done, 2 not run"), || format!("after deleting two: {status}"))?;
    // The study's sbatch options (here --hold) hold the resumed jobs too: release them.
    let (code, _, err) = cosim(c, &["sweep", "--resume", o]);
    check(code == 0, || format!("resume: {err}\n{}", c.logs()))?;
    check(err.contains("2 of 6 points to rerun"), || err.clone())?;
    let study = json(&out.join("study.json"));
    let sub = &study["submissions"][1];
    check(sub["indices"] == serde_json::json!([1, 4]) && sub["state"] == "submitted", || format!("{study}"))?;
    let (_, status, _) = cosim(c, &["sweep", "status", o]);
    check(status.contains("6 points: 4 done, 2 pending"), || format!("resumed and held: {status}"))?;
    let (array, agg) = (sub["array_job"].as_str().unwrap(), sub["aggregate_job"].as_str().unwrap());
    c.slurm("scontrol", &["release", array]);
    c.slurm("scontrol", &["release", agg]);
    let t0 = Instant::now();
    while !c.slurm("squeue", &["-h", "-j", &format!("{array},{agg}")]).trim().is_empty() {
        check(t0.elapsed() < Duration::from_secs(300), || format!("the resumed study did not end in 300 s\n{}", c.logs()))?;
        std::thread::sleep(Duration::from_millis(500));
    }
    check([0, 2, 3, 5].map(stamp).to_vec() == before, || "a point that had succeeded was rerun".into())?;
    let again = json(&out.join("sweep.json"));
    check(points(&again) == first, || format!("the rerun points differ: {again}"))?;
    check(again["aggregated_by_slurm_job"] == sub["aggregate_job"], || format!("{again}"))?;
    let (_, status, _) = cosim(c, &["sweep", "status", o]);
    check(status.contains("6 points: 6 done") && status.contains("tasks 1,4 submitted"), || status.clone())?;
    Ok(())
}

/// An unknown partition: sbatch's own message, exit 2, and the manifest
/// records the refused submission (nothing in the queue).
fn slurm_refuses_an_unknown_partition_with_its_message() -> Result<(), Failed> {
    let c = cluster()?;
    let d = tempfile::tempdir()?;
    let s = scenario(d.path());
    let out = d.path().join("study");
    let mut args = vec!["sweep", s.as_str()];
    args.extend(VARY);
    args.extend(["--out", out.to_str().unwrap(), "--backend", "slurm", "--partition", "no_such_partition"]);
    let (code, _, err) = cosim(c, &args);
    check(code == 2, || format!("exit {code}: {err}"))?;
    check(err.to_lowercase().contains("invalid partition"), || format!("not sbatch's message: {err}"))?;
    let study = json(&out.join("study.json"));
    check(study["submissions"][0]["state"] == "refused", || format!("{study}"))?;
    Ok(())
}

/// A 2-point study of the test oscillator that runs until something ends it
/// (`--stop 1e5`: 10^7 steps), held at submission. Task 0 is cancelled while
/// pending: it leaves the queue without having started; task 1 is released and, once
/// running, its processes (`scontrol listpids`) get SIGKILL (what a node failure does
/// to it: no summary, no exit code). `status` says `failed` with "left the Slurm queue without a result" for
/// both (never started / killed), and the aggregation job still runs and writes the
/// same into sweep.json. (Before, the cancelled task showed as `not run`.)
fn slurm_tasks_that_left_the_queue_without_a_result_are_failed() -> Result<(), Failed> {
    let c = cluster()?;
    let d = tempfile::tempdir()?;
    let s = scenario(d.path());
    let out = d.path().join("study");
    let o = out.to_str().unwrap();
    let (code, _, err) = cosim(c, &["sweep", &s, "--vary", "m1.k=1,2", "--stop", "1e5", "--out", o, "--backend", "slurm", "--time", "10", "--sbatch-option=--hold"]);
    check(code == 0, || format!("submission: {err}"))?;
    let study = json(&out.join("study.json"));
    let (array, agg) = (study["submissions"][0]["array_job"].as_str().unwrap().to_string(), study["submissions"][0]["aggregate_job"].as_str().unwrap().to_string());
    c.slurm("scancel", &[&format!("{array}_0")]);
    let t0 = Instant::now();
    loop {
        let (_, status, _) = cosim(c, &["sweep", "status", o]);
        if status.contains("2 points: 1 pending, 1 failed") {
            let line = status.lines().find(|l| l.starts_with("failed")).unwrap_or_default();
            check(line.contains("m1.k=1") && line.contains("left the Slurm queue without a result: it never started"), || format!("cancelled while pending: {status}"))?;
            break;
        }
        check(t0.elapsed() < Duration::from_secs(60), || format!("the cancelled task is not shown as failed: {status}"))?;
        std::thread::sleep(Duration::from_millis(300));
    }
    c.slurm("scontrol", &["release", &array]);
    let point1 = out.join("m1.k=2");
    let t0 = Instant::now();
    while !(c.slurm("squeue", &["-h", "-j", &format!("{array}_1"), "-o", "%T"]).trim() == "RUNNING" && point1.join("results.csv").exists()) {
        check(t0.elapsed() < Duration::from_secs(120), || format!("task 1 does not run\n{}", c.logs()))?;
        std::thread::sleep(Duration::from_millis(200));
    }
    let (_, status, _) = cosim(c, &["sweep", "status", o]);
    check(status.contains("2 points: 1 running, 1 failed"), || format!("task 1 running: {status}"))?;
    // What a node failure does to the task: SIGKILL to each of its processes
    // (`scancel --signal=KILL` would cancel the job, SIGTERM first).
    let job = c.slurm("squeue", &["-h", "-j", &format!("{array}_1"), "-o", "%A"]).trim().to_string();
    let listing = c.slurm("scontrol", &["listpids", &job]);
    let pids: Vec<i32> = listing.lines().filter_map(|l| l.split_whitespace().next()?.parse().ok()).collect();
    check(!pids.is_empty(), || format!("no processes of job {job}: {listing}"))?;
    for pid in pids {
        let _ = nix::sys::signal::kill(nix::unistd::Pid::from_raw(pid), nix::sys::signal::Signal::SIGKILL);
    }
    c.slurm("scontrol", &["release", &agg]);
    let t0 = Instant::now();
    while !c.slurm("squeue", &["-h", "-j", &format!("{array},{agg}")]).trim().is_empty() {
        check(t0.elapsed() < Duration::from_secs(120), || format!("the study did not end\n{}", c.logs()))?;
        std::thread::sleep(Duration::from_millis(300));
    }
    check(!point1.join("summary.json").exists() && !point1.join("exit_code").exists(), || {
        let read = |f: &str| std::fs::read_to_string(point1.join(f)).unwrap_or_default();
        format!("the killed task wrote a result: exit code {:?}, summary {}, run.log {}", read("exit_code"), read("summary.json"), read("run.log"))
    })?;
    let (_, status, _) = cosim(c, &["sweep", "status", o]);
    check(status.contains("2 points: 2 failed"), || format!("after the kill: {status}"))?;
    let killed = status.lines().find(|l| l.contains("m1.k=2")).unwrap_or_default();
    check(killed.contains("left the Slurm queue without a result: the run was killed"), || format!("killed task: {status}"))?;
    let sweep = json(&out.join("sweep.json"));
    check(sweep["aggregated_by_slurm_job"] == agg.as_str() && sweep["failed"] == 2, || format!("{sweep}"))?;
    for p in sweep["points"].as_array().unwrap() {
        check(p["state"] == "failed" && p["error"].as_str().is_some_and(|e| e.starts_with("left the Slurm queue without a result")), || format!("sweep.json: {p}"))?;
    }
    Ok(())
}

/// The E6 units of the shipped coupled scenario, exported once per test
/// process into `<target>/cosim-test-e6-fmus`.
fn e6_fmus() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| export("cosim-test-e6-fmus", &["combustion", "crank_train", "journal_bearing", "piston_skirt", "ring_pack"]))
}

/// `scenarios/e6_1800rpm_coupled.toml` as shipped (adaptive settling, two
/// recorded cycles), its FMUs and load table pointed at absolute paths.
fn e6_scenario(dir: &Path) -> String {
    let shipped = workspace().join("scenarios");
    let text = std::fs::read_to_string(shipped.join("e6_1800rpm_coupled.toml")).unwrap();
    let fmus = text.matches("\"../dist/").count();
    assert!(fmus == 6 && text.contains("\"e6_dyno_load.csv\""), "the shipped scenario changed: {fmus} FMUs from ../dist/");
    let text = text.replace("\"../dist/", &format!("\"{}/", e6_fmus().display())).replace("\"e6_dyno_load.csv\"", &format!("\"{}\"", shipped.join("e6_dyno_load.csv").display()));
    let p = dir.join("e6_1800rpm_coupled.toml");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// `cosim sweep SCENARIO VARY... --out OUT` on this machine, or with `slurm`
/// on the cluster (`--wait`); Err with its output unless it exits 0.
fn e6_sweep(c: &Cluster, scenario: &str, vary: &[&str], out: &Path, slurm: bool) -> Result<String, Failed> {
    let mut args = vec!["sweep", scenario, "--out", out.to_str().unwrap()];
    args.extend(vary);
    if slurm {
        args.extend(["--backend", "slurm", "--time", "30", "--cpus-per-task", "1", "--wait"]);
    }
    let t0 = Instant::now();
    let (code, _, err) = cosim(c, &args);
    eprintln!("{} {vary:?}: {:.0} s", if slurm { "slurm" } else { "local" }, t0.elapsed().as_secs_f64());
    check(code == 0, || format!("sweep {vary:?} (slurm: {slurm}) exit {code}: {err}\n{}", if slurm { c.logs() } else { String::new() }))?;
    Ok(err)
}

/// `comparison.csv`: the run labels and each metric's values by name.
fn comparison(path: &Path) -> (Vec<String>, Vec<(String, Vec<Option<f64>>)>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    // Labels hold commas (`a=1,b=2`), quoted by RFC 4180.
    let fields = |l: &str| -> Vec<String> {
        let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
        let mut chars = l.chars().peekable();
        while let Some(ch) = chars.next() {
            match (ch, quoted) {
                ('"', true) if chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                ('"', _) => quoted = !quoted,
                (',', false) => out.push(std::mem::take(&mut cur)),
                _ => cur.push(ch),
            }
        }
        out.push(cur);
        out
    };
    let labels = fields(lines.next().unwrap_or_default()).split_off(2);
    let rows = lines.map(fields).map(|f| (f[0].clone(), f[2..].iter().map(|v| v.parse().ok()).collect())).collect();
    (labels, rows)
}

fn metric<'a>(rows: &'a [(String, Vec<Option<f64>>)], name: &str) -> Result<&'a [Option<f64>], Failed> {
    rows.iter().find(|r| r.0 == name).map(|r| r.1.as_slice()).ok_or_else(|| format!("no metric `{name}` in comparison.csv: {:?}", rows.iter().map(|r| &r.0).collect::<Vec<_>>()).into())
}

/// Every point of two studies of the same design: the same labels, states,
/// results.csv bytes and `engine` section of summary.json; and the same
/// comparison.csv and correlations.csv bytes. Returns the number of points.
fn same_numbers(local: &Path, remote: &Path) -> Result<usize, Failed> {
    let (a, b) = (json(&local.join("sweep.json")), json(&remote.join("sweep.json")));
    check(a["backend"] == "local" && b["backend"] == "slurm", || format!("{a}\n{b}"))?;
    let (pa, pb) = (points(&a), points(&b));
    check(!pa.is_empty() && pa.iter().all(|p| p.1 == 0 && p.2 == "ok" && !p.3.is_empty()), || format!("local points: {a}"))?;
    check(pa == pb, || format!("results.csv differs between the backends:\n{a}\n{b}"))?;
    for p in &pa {
        let (sa, sb) = (json(&local.join(&p.0).join("summary.json")), json(&remote.join(&p.0).join("summary.json")));
        check(sa["engine"].is_object() && sa["engine"] == sb["engine"], || format!("{}: the engine metrics differ:\n{}\n{}", p.0, sa["engine"], sb["engine"]))?;
    }
    for f in ["comparison.csv", "correlations.csv"] {
        let (x, y) = (std::fs::read(local.join(f)), std::fs::read(remote.join(f)));
        check(x.is_ok() && x.ok() == y.ok(), || format!("{f} differs between the backends (or is missing)"))?;
    }
    Ok(pa.len())
}

/// `value` is the README's printed `quoted` at its rounding (half of `digit`, plus 1e-4 relative).
fn pin(what: &str, value: Option<f64>, quoted: f64, digit: f64) -> Result<(), Failed> {
    let tol = 0.5 * digit + 1e-4 * quoted.abs();
    check(value.is_some_and(|v| (v - quoted).abs() <= tol), || format!("{what}: the study gives {value:?}, the README says {quoted} (tolerance {tol:e})"))
}

/// The README's two shipped studies (crank offset, 5 points; ring height, 2
/// points) on the shipped coupled scenario, full points (settled, two recorded
/// cycles), run by both backends: every point's results.csv and engine metrics
/// bit-identical, the same comparison.csv; and the Slurm study's comparison.csv
/// gives the README's tables (pins at the printed rounding; the same figures
/// `tests/tests/e6_engine.rs::the_design_studies_give_the_readme_tables` pins from
/// single runs).
fn slurm_e6_runs_the_shipped_studies_with_the_local_numbers() -> Result<(), Failed> {
    let c = cluster()?;
    let d = tempfile::tempdir()?;
    let sc = e6_scenario(d.path());
    for (name, vary) in [("offset", "crank.crank_offset=0,0.001,0.002,0.003,0.004"), ("ring_height", "ring.height=0.003,0.004")] {
        let (local, remote) = (d.path().join(format!("local_{name}")), d.path().join(format!("slurm_{name}")));
        e6_sweep(c, &sc, &["--vary", vary], &local, false)?;
        let err = e6_sweep(c, &sc, &["--vary", vary], &remote, true)?;
        let n = same_numbers(&local, &remote)?;
        check(err.contains(&format!("{n} points: {n} done")), || format!("no progress to the end: {err}"))?;
        let (_, rows) = comparison(&remote.join("comparison.csv"));
        if name == "offset" {
            for (k, (f, w)) in [(1042.0, 36.17), (1008.0, 36.02), (973.0, 35.88), (939.0, 35.76), (906.0, 35.66)].into_iter().enumerate() {
                pin(&format!("offset {k} mm: skirt peak side force [N]"), metric(&rows, "skirt peak side force")?[k], f, 1.0)?;
                pin(&format!("offset {k} mm: skirt friction power loss [W]"), metric(&rows, "skirt mean power loss")?[k], w, 0.01)?;
            }
        } else {
            for (k, (w, dt)) in [(46.4, 1.18), (55.5, 0.96)].into_iter().enumerate() {
                pin(&format!("ring height {}: ring friction power loss [W]", 3 + k), metric(&rows, "ring mean power loss")?[k], w, 0.1)?;
                pin(&format!("ring height {}: largest temperature rise [K]", 3 + k), metric(&rows, "ring max temperature rise")?[k], dt, 0.01)?;
            }
        }
    }
    Ok(())
}

/// Spearman's rho with average ranks for ties, written here apart from
/// engine-report's (the expected values of correlations.csv).
fn rank_correlation(x: &[f64], y: &[f64]) -> f64 {
    let ranks = |v: &[f64]| -> Vec<f64> {
        v.iter().map(|a| {
            let below = v.iter().filter(|b| *b < a).count() as f64;
            let equal = v.iter().filter(|b| *b == a).count() as f64;
            below + (equal + 1.0) / 2.0
        }).collect()
    };
    let (rx, ry) = (ranks(x), ranks(y));
    let n = x.len() as f64;
    let m = (n + 1.0) / 2.0;
    let cov: f64 = rx.iter().zip(&ry).map(|(a, b)| (a - m) * (b - m)).sum();
    let var = |r: &[f64]| r.iter().map(|a| (a - m).powi(2)).sum::<f64>();
    cov / (var(&rx) * var(&ry)).sqrt()
}

/// The README's 32-point Latin hypercube over the crank offset (0-4 mm) and
/// the ring height (3-4 mm), seed 1, full points, on the cluster: 32 points
/// done; one value in each of the 32 equal strata of each range; comparison.md
/// with its design section, the best point by the smallest total friction power
/// loss (the smallest of comparison.csv's row, found here), correlations.csv
/// equal to rank correlations computed here from comparison.csv and the
/// study's settings, the directions the README's one-factor studies show (side
/// force and skirt loss fall with the offset, the ring loss rises with its
/// height), and the scatter and overlay plots written. Three of the points are
/// run on this machine too, bit-identical. `COSIM_SLURM_KEEP_STUDY=DIR` keeps a
/// copy of the study in DIR (the README's figure is from one).
fn slurm_e6_runs_a_32_point_lhs_study_with_its_comparison_and_plots() -> Result<(), Failed> {
    let c = cluster()?;
    let d = tempfile::tempdir()?;
    let sc = e6_scenario(d.path());
    let out = d.path().join("lhs");
    let design = ["--vary", "crank.crank_offset=0:0.004", "--vary", "ring.height=0.003:0.004", "--samples", "32", "--design", "lhs", "--seed", "1"];
    let err = e6_sweep(c, &sc, &design, &out, true)?;
    check(err.contains("32 points: 32 done"), || format!("no progress to the end: {err}"))?;
    let sweep = json(&out.join("sweep.json"));
    let study = json(&out.join("study.json"));
    check(sweep["failed"] == 0 && sweep["aggregated_by_slurm_job"] == study["submissions"][0]["aggregate_job"], || format!("{sweep}"))?;
    // The design: one value per stratum of each range.
    let value = |p: &serde_json::Value, t: &str| -> f64 { p["settings"].as_array().unwrap().iter().find_map(|s| s.as_str()?.strip_prefix(t)?.strip_prefix('=')?.parse().ok()).unwrap() };
    let pts = study["points"].as_array().unwrap();
    let (offset, height): (Vec<f64>, Vec<f64>) = pts.iter().map(|p| (value(p, "crank.crank_offset"), value(p, "ring.height"))).unzip();
    for (x, lo, hi) in [(&offset, 0.0, 0.004), (&height, 0.003, 0.004)] {
        // 1e-9: a value on a stratum's lower edge (0.00375 = 3 mm + 24/32 mm) is in it, whatever the division rounds to.
        let mut strata: Vec<usize> = x.iter().map(|v| (((v - lo) / (hi - lo)) * 32.0 + 1e-9).floor() as usize).collect();
        strata.sort_unstable();
        check(strata == (0..32).collect::<Vec<_>>(), || format!("not a Latin hypercube: {x:?}"))?;
    }
    let (labels, rows) = comparison(&out.join("comparison.csv"));
    let names: Vec<&str> = pts.iter().map(|p| p["label"].as_str().unwrap()).collect();
    check(labels == names, || format!("comparison.csv columns {labels:?}, points {names:?}"))?;
    let md = std::fs::read_to_string(out.join("comparison.md"))?;
    check(md.contains("## Design study") && md.contains("32 points with results over `crank.crank_offset`, `ring.height`."), || md.clone())?;
    let total = metric(&rows, "total friction power loss")?;
    let best = (0..32).min_by(|&a, &b| total[a].unwrap_or(f64::NAN).total_cmp(&total[b].unwrap_or(f64::NAN))).unwrap();
    check(md.contains(&format!("Best point by the smallest total friction power loss: **{}**", labels[best])), || format!("best point is {} ({:?} W): {md}", labels[best], total[best]))?;
    // correlations.csv against rho computed here.
    let (_, corr) = comparison(&out.join("correlations.csv"));
    let rho = |name: &str| -> Result<(f64, f64), Failed> {
        let y: Vec<f64> = metric(&rows, name)?.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
        let here = (rank_correlation(&offset, &y), rank_correlation(&height, &y));
        let file = metric(&corr, name)?;
        check(file.len() == 2 && file[0].is_some_and(|r| (r - here.0).abs() < 1e-12) && file[1].is_some_and(|r| (r - here.1).abs() < 1e-12), || format!("{name}: correlations.csv {file:?}, computed here {here:?}"))?;
        eprintln!("rank correlation of {name}: offset {:+.3}, ring height {:+.3}", here.0, here.1);
        Ok(here)
    };
    let own = format!("The parameters' own rank correlation in this design: `crank.crank_offset` with `ring.height` {:+.2}.", rank_correlation(&offset, &height));
    check(md.contains(&own), || format!("comparison.md lacks `{own}`"))?;
    let side = rho("skirt peak side force")?;
    let skirt = rho("skirt mean power loss")?;
    let ring = rho("ring mean power loss")?;
    rho("total friction power loss")?;
    check(side.0 < -0.9 && skirt.0 < -0.5 && ring.1 > 0.9, || format!("directions: side force {side:?}, skirt loss {skirt:?}, ring loss {ring:?}"))?;
    // Hand estimate of the side force's slope: N = F tan(phi) with sin(phi) = (r sin(theta) - offset) / l
    // (e6_data: r = 55.5625 mm, l = 241.3 mm), so dN/d(offset) = -F / (l cos^3 phi), with the axial
    // force F = N / tan(phi) of the point with the smallest offset at its peak angle. Measured: -31.0
    // N/mm expected, -33.7 N/mm by least squares (the peak moves later with the offset, +0.7 deg/mm).
    let (force, angle) = (metric(&rows, "skirt peak side force")?, metric(&rows, "skirt peak side force angle")?);
    let k = (0..32).min_by(|&a, &b| offset[a].total_cmp(&offset[b])).unwrap();
    let (r, l) = (0.111125 / 2.0, 0.2413);
    let phi = ((r * angle[k].unwrap_or(f64::NAN).to_radians().sin() - offset[k]) / l).asin();
    let expected = -force[k].unwrap_or(f64::NAN) / phi.tan() / (l * phi.cos().powi(3));
    let y: Vec<f64> = force.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
    let (mx, my) = (offset.iter().sum::<f64>() / 32.0, y.iter().sum::<f64>() / 32.0);
    let slope = offset.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum::<f64>() / offset.iter().map(|a| (a - mx).powi(2)).sum::<f64>();
    eprintln!("side force against the offset: {:.1} N/mm, hand estimate {:.1} N/mm", slope * 1e-3, expected * 1e-3);
    check((slope / expected - 1.0).abs() < 0.15, || format!("side force slope {slope} N/m, the kinematic estimate {expected} N/m"))?;
    // Bit-identical to this machine's runs: a subset (the best point, the first and
    // the last), each run here with `cosim run` and its settings (the shipped
    // studies compare every point).
    let mut subset = vec![0, best, 31];
    subset.dedup();
    for k in subset {
        let local = d.path().join(format!("local_{k}"));
        let mut args = vec!["run".to_string(), sc.clone(), "--out".into(), local.display().to_string()];
        for set in pts[k]["settings"].as_array().unwrap() {
            args.extend(["--set".to_string(), set.as_str().unwrap().to_string()]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, _, err) = cosim(c, &args);
        check(code == 0, || format!("local run of point {k}: {err}"))?;
        let remote = out.join(&labels[k]);
        let same = std::fs::read(local.join("results.csv"))? == std::fs::read(remote.join("results.csv"))?;
        let (a, b) = (json(&local.join("summary.json")), json(&remote.join("summary.json")));
        check(same && a["engine"].is_object() && a["engine"] == b["engine"], || format!("point {k} ({}) differs from its run on this machine", labels[k]))?;
    }
    if let Some(keep) = std::env::var_os("COSIM_SLURM_KEEP_STUDY") {
        // The README's figure and table come from this study: keep a copy.
        let st = Command::new("cp").arg("-r").arg(&out).arg(&keep).status()?;
        check(st.success(), || format!("cp -r {} {keep:?}", out.display()))?;
    }
    for stem in ["scatter_crank.crank_offset", "scatter_ring.height", "compare_skirt", "compare_ring", "compare_bearing_loads"] {
        let png = std::fs::read(out.join("plots").join(format!("{stem}.png"))).unwrap_or_default();
        check(png.starts_with(b"\x89PNG") && out.join("plots").join(format!("{stem}.svg")).exists(), || format!("plot {stem} missing"))?;
        check(md.contains(&format!("plots/{stem}.png")), || format!("comparison.md does not show {stem}"))?;
    }
    Ok(())
}

fn main() {
    let args = Arguments::from_args();
    let missing: Vec<&str> = PROGRAMS.into_iter().filter(|p| program(p).is_none()).collect();
    let required = std::env::var("COSIM_REQUIRE_SLURM").is_ok_and(|v| v == "1");
    let tests: [(&str, fn() -> Result<(), Failed>); 7] = [
        ("slurm_study_matches_the_local_backend_bit_for_bit", slurm_study_matches_the_local_backend_bit_for_bit),
        ("slurm_sweep_from_python_matches_the_cli_bit_for_bit", slurm_sweep_from_python_matches_the_cli_bit_for_bit),
        ("slurm_resume_reruns_only_deleted_points_and_status_follows", slurm_resume_reruns_only_deleted_points_and_status_follows),
        ("slurm_refuses_an_unknown_partition_with_its_message", slurm_refuses_an_unknown_partition_with_its_message),
        ("slurm_tasks_that_left_the_queue_without_a_result_are_failed", slurm_tasks_that_left_the_queue_without_a_result_are_failed),
        ("slurm_e6_runs_the_shipped_studies_with_the_local_numbers", slurm_e6_runs_the_shipped_studies_with_the_local_numbers),
        ("slurm_e6_runs_a_32_point_lhs_study_with_its_comparison_and_plots", slurm_e6_runs_a_32_point_lhs_study_with_its_comparison_and_plots),
    ];
    let no_slurm = !missing.is_empty();
    if no_slurm {
        eprintln!(
            "\n*** Slurm tests NOT RUN: {} not found (apt-get install slurm-wlm munge){} ***\n",
            missing.join(", "),
            if required { "; COSIM_REQUIRE_SLURM=1, so they fail" } else { "; reported as ignored" }
        );
    }
    let listing = args.list;
    let filtered_out = |name: &str| args.filter.as_deref().is_some_and(|f| if args.exact { name != f } else { !name.contains(f) }) || args.skip.iter().any(|s| name.contains(s.as_str()));
    let any_to_run = tests.iter().any(|(n, _)| !filtered_out(n));
    if !no_slurm && !listing && any_to_run {
        // Build the FMUs before the cluster runs anything (the first test would race for them).
        let _ = fmus();
        if tests.iter().any(|(n, _)| n.starts_with("slurm_e6_") && !filtered_out(n)) {
            let _ = e6_fmus();
        }
        let _ = CLUSTER.set(Cluster::start());
    }
    let trials = tests
        .into_iter()
        .map(|(name, f)| {
            let t = if no_slurm && required {
                let m = missing.join(", ");
                Trial::test(name, move || Err(format!("Slurm is required (COSIM_REQUIRE_SLURM=1) but {m} not found").into()))
            } else {
                Trial::test(name, f)
            };
            t.with_ignored_flag(no_slurm && !required)
        })
        .collect();
    let conclusion = libtest_mimic::run(&args, trials);
    if let Some(Ok(c)) = CLUSTER.get() {
        c.stop();
    }
    conclusion.exit();
}
