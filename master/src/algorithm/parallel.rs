//! The worker pool of `[algorithm] threads > 1`: threads created once per run
//! (a fixed `rayon-core` pool; its scopes lend the units' `&mut` to the
//! threads without `unsafe`), and [`Workers::run`], which hands out a list of
//! per-unit jobs, heaviest first by the time each unit's job took the last
//! time, to whichever thread is free (work sharing over one counter).
//!
//! What runs here (the callers, in [`super::step`], [`super::propagation`],
//! [`super::rollback`]): the Jacobi `fmi2DoStep` of every unit, each level of
//! the propagation ([`crate::system::Ordering::levels`]), the state saves and
//! restores, the force units' interface Jacobians. Every job owns its unit's instance and buffers (`&mut`), so one
//! instance is never called from two threads at once; calls to one instance
//! from different threads one after another are allowed (FMI 2.0 section
//! 2.1.4 says nothing against it, FMI 3.0 section 2.2.1 neither). The caller
//! handles the jobs' results in the serial order afterwards, so the outcome,
//! values and failures alike, does not depend on which thread ran what.
//!
//! [`super::Master::run`] runs the whole loop on one of the pool's threads, so
//! that a list of jobs costs no hand-over between threads: the thread running
//! the loop takes jobs too, and the others, kept ready for the run (awake
//! for 200 us after a job, then in 100 us naps: [`with_helpers_awake`]),
//! join in.
//!
//! Why `rayon-core` and not a pool of our own: a persistent thread that runs
//! a job borrowing the master's buffers needs the borrow's lifetime erased,
//! which is `unsafe` outside a library that proves it sound (rayon's scope);
//! std's scoped threads are safe but spawn threads at every call, which cost
//! more than the jobs (the `threads = 2` of before this pool).
//!
//! Must never: decide anything about a result, call one instance from two
//! threads at once, or hang or unwind on a job's panic (the panic is caught
//! and becomes that job's failure, naming its unit).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering::Relaxed};
use std::sync::Mutex;
use std::time::Instant;

/// What a list of jobs does (each kind keeps its own measured cost per unit).
#[derive(Clone, Copy, Debug)]
pub(super) enum Phase {
    /// `fmi2DoStep` (Jacobi).
    Step,
    /// One level of the propagation: set inputs, read outputs.
    Propagate,
    /// `fmi2GetFMUstate` / `fmi2SetFMUstate` alone.
    State,
    /// An attempt's start: the state save and the force units'
    /// `fmi2GetDirectionalDerivative` (interface-Jacobian coupling).
    Start,
}

const PHASES: usize = 4;

/// The pool and what it has measured.
pub(super) struct Workers {
    /// Shared with [`super::Master::run`], which runs the whole loop on it.
    pub(super) pool: std::sync::Arc<rayon_core::ThreadPool>,
    threads: usize,
    /// Per phase, per unit: the smoothed time of its last jobs (ns), the order jobs are claimed in.
    cost: [Vec<u64>; PHASES],
}

impl Workers {
    /// A pool of `threads` threads for `units` units (`Err`: why the threads could not be made).
    pub(super) fn new(threads: usize, units: usize) -> Result<Workers, String> {
        let pool = rayon_core::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("cosim-worker-{i}"))
            // As much stack as a main thread: an FMU's step may need it.
            .stack_size(8 << 20)
            .build()
            .map_err(|e| format!("could not start {threads} worker threads: {e}"))?;
        Ok(Workers { pool: std::sync::Arc::new(pool), threads, cost: std::array::from_fn(|_| vec![0; units]) })
    }

    /// Run `work` on every job, on the pool's threads, the heaviest (by the
    /// last measured cost of `unit_of(job)` in `phase`) claimed first; a job
    /// whose `work` panicked gets `panicked` instead. Returns when every job is done.
    pub(super) fn run<T: Send>(
        &mut self,
        phase: Phase,
        jobs: &mut [T],
        unit_of: impl Fn(&T) -> usize,
        work: impl Fn(&mut T) + Sync,
        panicked: impl Fn(&mut T) + Sync,
    ) {
        let n = jobs.len();
        if n == 0 {
            return;
        }
        let units: Vec<usize> = jobs.iter().map(&unit_of).collect();
        let cost = &mut self.cost[phase as usize];
        let mut claim: Vec<usize> = (0..n).collect();
        // Heaviest first (a stable sort: equal costs keep the jobs' order).
        claim.sort_by(|&a, &b| cost[units[b]].cmp(&cost[units[a]]));
        let times: Vec<AtomicU64> = (0..n).map(|_| AtomicU64::new(0)).collect();
        let cells: Vec<Mutex<&mut T>> = jobs.iter_mut().map(Mutex::new).collect();
        let next = AtomicUsize::new(0);
        let drain = || loop {
            let k = next.fetch_add(1, Relaxed);
            if k >= n {
                break;
            }
            let j = claim[k];
            // Each job is claimed once (the counter), so its lock is never contended.
            let mut job = cells[j].lock().unwrap_or_else(|e| e.into_inner());
            let started = Instant::now();
            if catch_unwind(AssertUnwindSafe(|| work(&mut job))).is_err() {
                panicked(&mut job);
            }
            times[j].store(started.elapsed().as_nanos() as u64, Relaxed);
        };
        let helpers = self.threads.min(n) - 1;
        if helpers == 0 {
            drain();
        } else {
            // Inline when the caller is on the pool already (`Master::run`): the
            // helpers' drains wait in this thread's queue, and one no other thread
            // has taken by the time this one has drained the jobs it runs itself
            // (finding nothing left), so this thread never waits for a thread to
            // wake. Called from outside the pool (`Execution::step` driven by
            // hand) it hands the jobs to the pool and waits.
            self.pool.install(|| {
                rayon_core::scope(|s| {
                    for _ in 0..helpers {
                        s.spawn(|_| drain());
                    }
                    drain();
                })
            });
        }
        for (j, t) in times.iter().enumerate() {
            let c = &mut cost[units[j]];
            *c = (3 * *c + t.load(Relaxed)) / 4;
        }
    }
}

impl Workers {
    /// The pool and its size, for [`with_helpers_awake`].
    pub(super) fn pool(&self) -> (std::sync::Arc<rayon_core::ThreadPool>, usize) {
        (self.pool.clone(), self.threads)
    }
}

/// How long a helper stays awake after its last job ([`with_helpers_awake`]).
const AWAKE_AFTER_JOB: std::time::Duration = std::time::Duration::from_micros(200);
/// A helper's nap when no job came for [`AWAKE_AFTER_JOB`].
const NAP: std::time::Duration = std::time::Duration::from_micros(100);

/// Run `body` (a whole run's loop) on one of `pool`'s `threads` threads while the
/// others wait for jobs: each runs a helper that takes the jobs `body`'s
/// lists put out (`rayon_core::yield_now`), awake for [`AWAKE_AFTER_JOB`]
/// after its last job (the next list of an attempt comes within it; a
/// thread put to sleep by the pool and woken for a list of 20 to 60 us of
/// jobs arrives too late), then in naps of [`NAP`] (a helper awake on a core
/// other processes want slows them, the loop among them: the inline-4's
/// end-to-end tests, running side by side, took five times as long with
/// helpers awake throughout). A job a napping helper misses the loop runs
/// itself, at no cost. The helpers end when `body` returns; one that never
/// started runs then on the calling thread, finds the stop flag and returns.
pub(super) fn with_helpers_awake<R: Send>(pool: &rayon_core::ThreadPool, threads: usize, body: impl FnOnce() -> R + Send) -> R {
    let stop = std::sync::atomic::AtomicBool::new(false);
    pool.install(|| {
        rayon_core::scope(|s| {
            for _ in 1..threads {
                s.spawn(|_| {
                    let mut last_job = Instant::now();
                    while !stop.load(Relaxed) {
                        match rayon_core::yield_now() {
                            Some(rayon_core::Yield::Executed) => last_job = Instant::now(),
                            // Awake for a while after a job (the next list comes within
                            // an attempt), then in short naps: a helper awake on a core
                            // others want slows them, the loop among them.
                            _ if last_job.elapsed() < AWAKE_AFTER_JOB => std::thread::yield_now(),
                            _ => std::thread::sleep(NAP),
                        }
                    }
                });
            }
            let r = body();
            stop.store(true, Relaxed);
            r
        })
    })
}

/// The failure of a job that panicked on a worker thread, naming its unit and call.
pub(super) fn panicked(instance: &str, call: &'static str, time: f64) -> crate::fmi::CallError {
    crate::fmi::CallError {
        instance: instance.to_string(),
        call,
        status: crate::fmi::FailStatus::Fatal,
        time,
        messages: vec![format!("the worker thread running `{instance}`'s {call} panicked")],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_job_runs_once_and_a_panic_becomes_that_jobs_result() {
        let mut w = Workers::new(2, 6).unwrap();
        // (unit, runs, panicked)
        let mut jobs: Vec<(usize, u32, bool)> = (0..6).map(|u| (u, 0, false)).collect();
        for _ in 0..3 {
            w.run(
                Phase::Step,
                &mut jobs,
                |j| j.0,
                |j| {
                    j.1 += 1;
                    if j.0 == 4 {
                        panic!("unit 4 fails");
                    }
                },
                |j| j.2 = true,
            );
        }
        // Three rounds: every job ran three times, in place; only unit 4 panicked.
        assert_eq!(jobs, (0..6).map(|u| (u, 3, u == 4)).collect::<Vec<_>>());
    }

    #[test]
    fn jobs_run_on_two_threads_at_once() {
        // Two jobs that each wait for the other: they finish only when they
        // run at the same time (serially the first would wait forever; the
        // wait is bounded so a failing test ends).
        let mut w = Workers::new(2, 2).unwrap();
        let arrived = AtomicUsize::new(0);
        let mut jobs = vec![(0usize, false), (1usize, false)];
        w.run(
            Phase::Step,
            &mut jobs,
            |j| j.0,
            |j| {
                arrived.fetch_add(1, Relaxed);
                let start = Instant::now();
                while arrived.load(Relaxed) < 2 && start.elapsed().as_secs_f64() < 5.0 {
                    std::thread::yield_now();
                }
                j.1 = arrived.load(Relaxed) == 2;
            },
            |_| {},
        );
        assert!(jobs.iter().all(|j| j.1), "the two jobs did not overlap: {jobs:?}");
    }
}
