//! `cosim sweep`: write a study down, run it (locally or on Slurm), resume it,
//! report its status, and aggregate it into `sweep.json` and the comparison.
//! Bad input (exit 2) is found before anything runs or is submitted.

use super::{Env, ExitCode};
use crate as cosim;
use clap::{Args, Subcommand};
use cosim::sweep::slurm::{self, SlurmOptions};
use cosim::sweep::study::{self, Backend, DesignSpec, PointSpec, Study};
use cosim::sweep::{self as sw, design::Sampling};
use std::path::{Path, PathBuf};

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    action: Option<Action>,
    /// The scenario (not with --resume).
    scenario: Option<PathBuf>,
    /// A parameter and its values, UNIT.VAR=v1,v2,... (the points are all combinations), or a range UNIT.VAR=lo:hi sampled by --samples (repeatable).
    #[arg(long = "vary", value_name = "UNIT.VAR=v1,v2,...|lo:hi")]
    vary: Vec<String>,
    /// Output folder: the manifest study.json, one sub-folder per point, sweep.json and the comparison.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Settings applied to every point: UNIT.VAR=VALUE (repeatable).
    #[arg(long = "set", value_name = "UNIT.VAR=VALUE")]
    set: Vec<String>,
    /// Override the stop time of every point [s].
    #[arg(long)]
    stop: Option<f64>,
    /// Run every unit of every point in its own host process (passed to each point's `cosim run`).
    #[arg(long)]
    isolate_all: bool,
    /// Parallel runs (local: default the number of cores; slurm: at most this many tasks at once).
    #[arg(long)]
    jobs: Option<usize>,
    /// Points sampled over the ranges (each combined with every combination of the lists).
    #[arg(long)]
    samples: Option<usize>,
    /// How the ranges are sampled: lhs (Latin hypercube) or sobol (scrambled Sobol).
    #[arg(long, default_value = "lhs")]
    design: String,
    /// Seed of the sampled design.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The response the comparison picks the best point by: NAME (smallest), min:NAME or max:NAME
    /// (a row of comparison.csv; default min:total friction power loss).
    #[arg(long, value_name = "[min:|max:]RESPONSE")]
    best: Option<String>,
    /// Where the points run: local (this machine) or slurm (one job array; default local, or the study's own with --resume).
    #[arg(long)]
    backend: Option<String>,
    /// Slurm: sbatch --partition.
    #[arg(long)]
    partition: Option<String>,
    /// Slurm: sbatch --time of each point (e.g. 30, 2:00:00).
    #[arg(long)]
    time: Option<String>,
    /// Slurm: sbatch --cpus-per-task.
    #[arg(long)]
    cpus_per_task: Option<u32>,
    /// Slurm: sbatch --mem of each point (e.g. 2G).
    #[arg(long)]
    mem: Option<String>,
    /// Slurm: a further sbatch option, one argument (e.g. --sbatch-option=--account=eng; repeatable).
    #[arg(long = "sbatch-option", value_name = "OPTION", allow_hyphen_values = true)]
    sbatch_option: Vec<String>,
    /// Slurm: block until the study has ended, with progress.
    #[arg(long)]
    wait: bool,
    /// Rerun the points of the study in this folder that have no successful summary.json.
    #[arg(long, value_name = "OUT")]
    resume: Option<PathBuf>,
}

#[derive(Subcommand)]
enum Action {
    /// The state of each point of a study: done, running, pending, failed, interrupted, not run.
    Status { out: PathBuf },
    /// Write sweep.json and the comparison from the point folders (the Slurm aggregation job).
    #[command(hide = true)]
    Aggregate { out: PathBuf },
    /// Run one point of a study (a Slurm array task).
    #[command(hide = true)]
    Point { out: PathBuf, index: usize },
}

fn bad(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(2)
}

/// The whole `cosim sweep` command.
pub fn main(a: SweepArgs, env: &Env) -> ExitCode {
    match &a.action {
        Some(Action::Status { out }) => return status(out),
        Some(Action::Aggregate { out }) => return aggregate_cmd(out),
        Some(Action::Point { out, index }) => return point(out, *index, env),
        None => {}
    }
    if a.jobs == Some(0) {
        return bad("--jobs 0: at least one parallel run is needed");
    }
    if let Some(b) = &a.best {
        if let Err(e) = engine_report::parse_best(b) {
            return bad(format!("--best: {e}"));
        }
    }
    let backend = match a.backend.as_deref().map(str::parse::<Backend>).transpose() {
        Ok(b) => b,
        Err(e) => return bad(e),
    };
    let cli_slurm = SlurmOptions {
        partition: a.partition.clone(),
        time: a.time.clone(),
        cpus_per_task: a.cpus_per_task,
        mem: a.mem.clone(),
        max_parallel: None,
        options: a.sbatch_option.clone(),
    };
    if let Some(out) = &a.resume {
        if a.scenario.is_some() || !a.vary.is_empty() || a.samples.is_some() || !a.set.is_empty() || a.stop.is_some() || a.isolate_all {
            return bad("--resume OUT takes the scenario, settings and design of the study in OUT: give no scenario, --vary, --samples, --set, --stop or --isolate-all");
        }
        return resume(out, backend, &cli_slurm, &a, env);
    }
    let Some(scenario) = &a.scenario else { return bad("a scenario is needed (or --resume OUT, or `cosim sweep status OUT`)") };
    if a.vary.is_empty() {
        return bad("at least one --vary UNIT.VAR=v1,v2,... or UNIT.VAR=lo:hi is needed");
    }
    let factors = match sw::parse_varies(&a.vary) {
        Ok(v) => v,
        Err(e) => return bad(e),
    };
    let sampling: Sampling = match a.design.parse() {
        Ok(s) => s,
        Err(e) => return bad(e),
    };
    let settings = match sw::design::design_points(&factors, a.samples, sampling, a.seed) {
        Ok(p) => p,
        Err(e) => return bad(e),
    };
    if sampling == Sampling::Sobol && a.samples.is_some_and(|n| !n.is_power_of_two()) {
        eprintln!("warning: --samples {}: a Sobol design is balanced at a power of two points", a.samples.unwrap_or(0));
    }
    let mut table = SlurmOptions::default();
    for (k, p) in settings.iter().enumerate() {
        let all: Vec<String> = a.set.iter().chain(p).cloned().collect();
        match super::load(scenario, &all, a.stop, a.isolate_all) {
            Ok(sys) if k == 0 => table = sys.scenario.sweep_slurm.clone(),
            Ok(_) => {}
            Err(e) => return bad(format!("point {}: {e}", sw::label(k, p))),
        }
    }
    let points: Vec<PointSpec> = settings.into_iter().enumerate().map(|(index, s)| PointSpec { index, label: sw::label(index, &s), settings: s, attempts: Vec::new() }).collect();
    for (k, p) in points.iter().enumerate() {
        if let Some(q) = points[..k].iter().find(|q| q.label == p.label) {
            return bad(format!("points {} and {} have the same settings `{}` (a range too narrow for 6 significant digits?)", q.index, p.index, p.label));
        }
    }
    let backend = backend.unwrap_or(Backend::Local);
    if backend == Backend::Slurm {
        if let Err(e) = slurm::sbatch() {
            return bad(e);
        }
    }
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("results").join(format!("{}_sweep", scenario.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or("run".into()))));
    let scenario_abs = study::absolute(scenario);
    let sha = match study::sha256(&scenario_abs) {
        Ok(h) => h,
        Err(e) => return bad(e),
    };
    let mut slurm_opts = table.merged(&cli_slurm);
    slurm_opts.max_parallel = a.jobs.filter(|_| backend == Backend::Slurm);
    let parameters = factors.iter().map(|f| f.target().to_string()).collect();
    let s = Study {
        format: 1,
        scenario: scenario_abs,
        scenario_sha256: sha,
        cosim: env.exe.clone(),
        out: study::absolute(&out),
        set: a.set.clone(),
        stop: a.stop,
        isolate_all: a.isolate_all,
        design: DesignSpec { vary: a.vary.clone(), samples: a.samples, sampling, seed: a.seed, parameters },
        best: a.best.clone(),
        backend,
        slurm: slurm_opts,
        submissions: Vec::new(),
        local_pid: None,
        points,
    };
    if let Err(e) = s.write().and_then(|_| s.write_points()) {
        return bad(e);
    }
    let all: Vec<usize> = s.points.iter().map(|p| p.index).collect();
    launch(s, &all, a.jobs, a.wait, env)
}

/// Run or submit the points `indices` of a written study.
fn launch(mut s: Study, indices: &[usize], jobs: Option<usize>, wait: bool, env: &Env) -> ExitCode {
    s.cosim = env.exe.clone();
    match s.backend {
        Backend::Local => run_local(s, indices, jobs, env),
        Backend::Slurm => {
            s.local_pid = None;
            let sub = match slurm::submit(&mut s, indices) {
                Ok(sub) => sub,
                Err(e) => return bad(e),
            };
            let (array, agg) = (sub.array_job.unwrap_or_default(), sub.aggregate_job.unwrap_or_default());
            eprintln!(
                "sweep: {} points submitted: array job {array} (tasks {}), aggregation job {agg} after it; `cosim sweep status {}` shows the progress",
                indices.len(),
                slurm::array_spec(indices),
                s.out.display()
            );
            if !wait {
                return ExitCode::SUCCESS;
            }
            if let Err(e) = slurm::wait(&s, std::time::Duration::from_secs(2)) {
                eprintln!("error: waiting for the study: {e}");
                return ExitCode::from(1);
            }
            let doc: Option<serde_json::Value> = std::fs::read_to_string(s.out.join(study::SWEEP_JSON)).ok().and_then(|t| serde_json::from_str(&t).ok());
            match doc {
                Some(d) if d["aggregated_by_slurm_job"].as_str() == Some(agg.as_str()) => {
                    let failed = d["failed"].as_u64().unwrap_or(0);
                    eprintln!("sweep: {} of {} points succeeded; {}", s.points.len() as u64 - failed, s.points.len(), s.out.join(study::SWEEP_JSON).display());
                    ExitCode::from(if failed == 0 { 0 } else { 1 })
                }
                _ => {
                    eprintln!("error: the aggregation job {agg} did not write sweep.json (see {})", s.out.join("slurm").join(format!("aggregate-{agg}.out")).display());
                    ExitCode::from(1)
                }
            }
        }
    }
}

fn run_local(mut s: Study, indices: &[usize], jobs: Option<usize>, env: &Env) -> ExitCode {
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    let interrupt = (env.interrupt)();
    s.local_pid = Some(std::process::id());
    if let Err(e) = s.write() {
        return bad(e);
    }
    eprintln!("sweep: {} points on {jobs} parallel runs into {}", indices.len(), s.out.display());
    let todo: Vec<&PointSpec> = s.points.iter().filter(|p| indices.contains(&p.index)).collect();
    sw::run_points(&s.cosim, &s, &todo, jobs, &interrupt);
    s.local_pid = None;
    let interrupted = interrupt.signal();
    let failed = match s.write().and_then(|_| aggregate(&s, interrupted.map(cosim::interrupt::name))) {
        Ok(f) => f,
        Err(e) => return bad(e),
    };
    eprintln!("sweep: {} of {} points succeeded; {}", s.points.len() - failed, s.points.len(), s.out.join(study::SWEEP_JSON).display());
    if let Some(sig) = interrupted {
        eprintln!("sweep: interrupted by {}", cosim::interrupt::name(sig));
        return ExitCode::from(cosim::interrupt::exit_code(sig) as u8);
    }
    ExitCode::from(if failed == 0 { 0 } else { 1 })
}

/// `sweep.json` and, when every point with results is an engine run, the
/// comparison with the design's parameters. Returns the points not ok.
fn aggregate(s: &Study, interrupted: Option<String>) -> Result<usize, String> {
    // On Slurm the aggregation runs after the whole array (afterany): a point
    // with no result has left the queue without one.
    let results: Vec<sw::PointResult> = s.points.iter().map(|p| if s.backend == Backend::Slurm { s.result_off_queue(p) } else { s.result(p) }).collect();
    let with_results: Vec<(&PointSpec, &sw::PointResult)> = s.points.iter().zip(&results).filter(|(_, r)| r.dir.join("results.csv").exists()).collect();
    let mut comparison = serde_json::Value::Null;
    if !with_results.is_empty() && with_results.iter().all(|(_, r)| r.dir.join("report.md").exists()) {
        let runs: Vec<(String, PathBuf)> = with_results.iter().map(|(_, r)| (r.label.clone(), r.dir.clone())).collect();
        let design = engine_report::StudyDesign {
            parameters: s.design.parameters.clone(),
            values: with_results.iter().map(|(p, _)| s.parameter_values(p).into_iter().map(|(_, v)| v).collect()).collect(),
            best: s.best.clone(),
        };
        match engine_report::compare_study(&runs, &s.out, &engine_report::ReportOptions::default(), Some(&design)) {
            Ok(_) => comparison = serde_json::json!("comparison.md"),
            Err(e) => eprintln!("warning: comparison: {e}"),
        }
    }
    s.write_sweep_json(&results, comparison, interrupted)
}

fn aggregate_cmd(out: &Path) -> ExitCode {
    let s = match Study::read(out) {
        Ok(s) => s,
        Err(e) => return bad(e),
    };
    match aggregate(&s, None) {
        Ok(failed) => {
            eprintln!("sweep: {} of {} points succeeded; {}", s.points.len() - failed, s.points.len(), s.out.join(study::SWEEP_JSON).display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// One point, as a Slurm array task runs it. The scheduler's signals reach
/// the run itself (same process group, not forwarded); this process outlives
/// the first one to record the exit code.
fn point(out: &Path, index: usize, env: &Env) -> ExitCode {
    let s = match Study::read(out) {
        Ok(s) => s,
        Err(e) => return bad(e),
    };
    let Some(p) = s.points.iter().find(|p| p.index == index) else { return bad(format!("{}: the study has no point {index}", out.display())) };
    // Handlers installed (the binary's Env), so a time limit's SIGTERM leaves this process to record the exit code.
    let _ = (env.interrupt)();
    eprintln!("sweep: point {index} `{}` into {}", p.label, s.dir(p).display());
    let code = sw::run_one(&env.exe, &s, p, None);
    eprintln!("sweep: point {index}: exit code {code}");
    ExitCode::from(code.clamp(0, 255) as u8)
}

fn pid_alive(pid: Option<u32>) -> bool {
    pid.and_then(|p| i32::try_from(p).ok()).is_some_and(|p| nix::sys::signal::kill(nix::unistd::Pid::from_raw(p), None).is_ok())
}

fn queue_of(s: &Study) -> Result<Option<slurm::Queue>, String> {
    if s.submissions.iter().any(|x| x.array_job.is_some()) {
        slurm::queue(s).map(Some)
    } else {
        Ok(None)
    }
}

fn status(out: &Path) -> ExitCode {
    let s = match Study::read(out) {
        Ok(s) => s,
        Err(e) => return bad(e),
    };
    let queue = match queue_of(&s) {
        Ok(q) => q,
        Err(e) => {
            eprintln!("warning: {e}: the scheduler's view is missing (pending points show as not run, running ones as failed)");
            None
        }
    };
    let local = pid_alive(s.local_pid);
    let mut states = Vec::new();
    println!("{:<12} {:<6} point", "state", "index");
    for p in &s.points {
        let st = slurm::point_status(&s, p, queue.as_ref(), local);
        let detail = match st.as_str() {
            "failed" | "interrupted" => {
                let r = if queue.is_some() { s.result_off_queue(p) } else { s.result(p) };
                let log = s.dir(p).join("run.log");
                let code = (r.exit_code >= 0).then(|| format!("exit code {}", r.exit_code));
                let mut parts: Vec<String> = match (code, r.error) {
                    (Some(c), Some(e)) => vec![format!("{c}: {e}")],
                    (c, e) => c.into_iter().chain(e).collect(),
                };
                if log.exists() {
                    parts.push(log.display().to_string());
                }
                format!(" ({})", parts.join("; "))
            }
            _ => String::new(),
        };
        println!("{st:<12} {:<6} {}{detail}", p.index, p.label);
        states.push(st);
    }
    println!("{}", slurm::counts(&states));
    for sub in &s.submissions {
        println!(
            "slurm: tasks {} {}: array job {}, aggregation job {}{}",
            slurm::array_spec(&sub.indices),
            sub.state,
            sub.array_job.as_deref().unwrap_or("-"),
            sub.aggregate_job.as_deref().unwrap_or("-"),
            sub.message.as_ref().map(|m| format!(" ({m})")).unwrap_or_default()
        );
    }
    if let Some(q) = &queue {
        for (id, st) in &q.aggregation {
            println!("slurm: aggregation job {id} {}", st.to_lowercase());
        }
    }
    if local {
        println!("local: the sweep runs (process {})", s.local_pid.unwrap_or(0));
    }
    let sj = s.out.join(study::SWEEP_JSON);
    println!("{}: {}", sj.display(), if sj.exists() { "written" } else { "not yet written" });
    ExitCode::SUCCESS
}

fn resume(out: &Path, backend: Option<Backend>, cli_slurm: &SlurmOptions, a: &SweepArgs, env: &Env) -> ExitCode {
    let mut s = match Study::read(out) {
        Ok(s) => s,
        Err(e) => return bad(e),
    };
    match study::sha256(&s.scenario) {
        Ok(h) if h == s.scenario_sha256 => {}
        Ok(_) => return bad(format!("{}: the scenario changed since the study was written; start a new study (another --out)", s.scenario.display())),
        Err(e) => return bad(e),
    }
    if pid_alive(s.local_pid) {
        return bad(format!("{}: the study is still running (process {})", out.display(), s.local_pid.unwrap_or(0)));
    }
    if let Ok(Some(q)) = queue_of(&s) {
        if q.busy() {
            return bad(format!("{}: the study still has jobs in the Slurm queue (`cosim sweep status {}`)", out.display(), out.display()));
        }
    }
    if let Some(b) = backend {
        s.backend = b;
    }
    if s.backend == Backend::Slurm {
        if let Err(e) = slurm::sbatch() {
            return bad(e);
        }
    }
    s.slurm = s.slurm.merged(cli_slurm);
    if let Some(j) = a.jobs {
        s.slurm.max_parallel = Some(j);
    }
    if a.best.is_some() {
        s.best = a.best.clone();
    }
    let todo: Vec<usize> = s.points.iter().filter(|p| !s.succeeded(p)).map(|p| p.index).collect();
    if todo.is_empty() {
        eprintln!("sweep: every point of {} has succeeded; nothing to rerun", out.display());
        return match aggregate(&s, None) {
            Ok(_) => ExitCode::SUCCESS,
            Err(e) => bad(e),
        };
    }
    eprintln!("sweep: resuming {}: {} of {} points to rerun", out.display(), todo.len(), s.points.len());
    for &i in &todo {
        if let Err(e) = s.archive_attempt(i) {
            return bad(e);
        }
    }
    if let Err(e) = s.write().and_then(|_| s.write_points()) {
        return bad(e);
    }
    launch(s, &todo, a.jobs, a.wait, env)
}
