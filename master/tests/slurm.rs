//! `cosim sweep --backend slurm` against a real Slurm: a single-node cluster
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

fn main() {
    let args = Arguments::from_args();
    let missing: Vec<&str> = PROGRAMS.into_iter().filter(|p| program(p).is_none()).collect();
    let required = std::env::var("COSIM_REQUIRE_SLURM").is_ok_and(|v| v == "1");
    let tests: [(&str, fn() -> Result<(), Failed>); 3] = [
        ("slurm_study_matches_the_local_backend_bit_for_bit", slurm_study_matches_the_local_backend_bit_for_bit),
        ("slurm_resume_reruns_only_deleted_points_and_status_follows", slurm_resume_reruns_only_deleted_points_and_status_follows),
        ("slurm_refuses_an_unknown_partition_with_its_message", slurm_refuses_an_unknown_partition_with_its_message),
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
