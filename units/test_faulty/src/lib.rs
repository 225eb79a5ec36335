//! `test_faulty`: a unit that fails on purpose, for the master's failure
//! tests. All behaviour is chosen by parameters (negative time = never):
//!
//! - `error_time`: `fmi2DoStep` returns `fmi2Error` for the step that would pass this time;
//! - `nan_time`: output `y` becomes NaN from this time on;
//! - `discard_time` with `discard_max_step`: steps past this time longer than
//!   `discard_max_step` are discarded (`fmi2Discard`), shorter ones pass;
//! - `terminate_time`: the unit asks to stop (`fmi2Discard` + `fmi2Terminated`)
//!   at the step that reaches this time;
//! - `jump_time`, `jump`: output `y` jumps by `jump` when a step passes `jump_time`
//!   (a discontinuity for the error control);
//! - `gain`, `offset`: the direct-feedthrough output `z = gain * u + offset`, for
//!   algebraic-loop tests (two instances in a loop converge when |gain1 gain2| < 1);
//! - `crash_time` with `crash_kind`: the `fmi2DoStep` that would pass this time
//!   brings the process down, as foreign code can, for the isolation tests:
//!   `"segfault"` (a real invalid memory access: SIGSEGV), `"abort"` (SIGABRT),
//!   `"exit"` (`exit(3)`), `"hang"` (never returns); `"leak"` instead allocates
//!   and never frees [`LEAK_BYTES`] (touched, so resident) in every step from then on.
//!
//! - `step_delay`: every `fmi2DoStep` first sleeps this long (a slow unit, for
//!   the tests of what a long run shows while it runs).
//! - `warn_time`: every step that ends at or after this time logs a warning
//!   (`fmi2Warning`, "warn_time = T s passed at t = END s") and goes on.
//! - `rendezvous` (a folder), `rendezvous_self`, `rendezvous_peer`, `rendezvous_wait`:
//!   at the start of its `k`-th `fmi2DoStep` the unit writes the file
//!   `rendezvous/<rendezvous_self>.<k>` and waits up to `rendezvous_wait` seconds for
//!   `rendezvous/<rendezvous_peer>.<k>`; the integer output `rendezvous_missed` counts
//!   the steps whose peer did not come. Two instances naming each other meet only
//!   if their steps run at the same time: the proof, without a wall-clock bound, that
//!   a master steps units at once (serially the first of them always misses).
//!
//! Output `y` is the integral of `1 + u` (no feedthrough), so results are checkable.
//! Never panics.

// `unsafe` only for the deliberate segfault of `crash_kind = "segfault"`.
#![deny(unsafe_code)]
use fmu_export::{declare_variables, integer, real, string, Ctx, ModelSpec, StepOutcome, Store, Unit, UnitError};

declare_variables! {
    pub fn variables;
    ERROR_TIME = real("error_time").parameter().start(-1.0).unit("s").describe("fail with fmi2Error when passing this time");
    NAN_TIME = real("nan_time").parameter().start(-1.0).unit("s").describe("output NaN from this time on");
    DISCARD_TIME = real("discard_time").parameter().start(-1.0).unit("s").describe("discard long steps after this time");
    DISCARD_MAX_STEP = real("discard_max_step").parameter().start(1e-3).unit("s").describe("longest step accepted after discard_time");
    TERMINATE_TIME = real("terminate_time").parameter().start(-1.0).unit("s").describe("ask to stop at this time");
    JUMP_TIME = real("jump_time").parameter().start(-1.0).unit("s").describe("y jumps by `jump` at this time");
    JUMP = real("jump").parameter().start(0.0).describe("size of the jump of y");
    CRASH_TIME = real("crash_time").parameter().start(-1.0).unit("s").describe("crash (crash_kind) when passing this time");
    CRASH_KIND = string("crash_kind").parameter().start_str("segfault").describe("segfault | abort | exit | hang | leak");
    WARN_TIME = real("warn_time").parameter().start(-1.0).unit("s").describe("log a warning in every step ending after this time");
    STEP_DELAY = real("step_delay").parameter().start(0.0).unit("s").describe("sleep this long in every fmi2DoStep (a slow unit)");
    GAIN = real("gain").parameter().start(0.0).describe("z = gain * u + offset");
    OFFSET = real("offset").parameter().start(0.0).describe("z = gain * u + offset");
    U = real("u").input().start(0.0).describe("input");
    Y = real("y").output().no_feedthrough().describe("integral of 1 + u");
    Z = real("z").output().depends_on(&["u"]).describe("gain * u + offset");
    RENDEZVOUS = string("rendezvous").parameter().start_str("").describe("folder of the step rendezvous (empty: none)");
    RENDEZVOUS_SELF = string("rendezvous_self").parameter().start_str("").describe("this unit's name in the rendezvous files");
    RENDEZVOUS_PEER = string("rendezvous_peer").parameter().start_str("").describe("the name of the unit this one waits for");
    RENDEZVOUS_WAIT = real("rendezvous_wait").parameter().start(5.0).unit("s").describe("how long a step waits for its peer");
    RENDEZVOUS_MISSED = integer("rendezvous_missed").output().no_feedthrough().describe("steps whose peer did not come within rendezvous_wait");
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Faulty {
    error_time: f64,
    nan_time: f64,
    discard_time: f64,
    discard_max_step: f64,
    terminate_time: f64,
    jump_time: f64,
    jump: f64,
    crash_time: f64,
    crash_kind: Crash,
    step_delay: f64,
    warn_time: f64,
    gain: f64,
    offset: f64,
    y: f64,
    nan: bool,
    rendezvous: Option<Rendezvous>,
    /// Steps made (the rendezvous files' number) and steps whose peer did not come.
    steps: u64,
    missed: i32,
}

/// Where and with whom a step waits (`rendezvous`).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct Rendezvous {
    folder: std::path::PathBuf,
    me: String,
    peer: String,
    wait: f64,
}

impl Rendezvous {
    /// Announce step `k` and wait for the peer's; false if it did not come in time.
    fn meet(&self, k: u64) -> bool {
        // A file that cannot be written is a peer that never comes: counted as missed.
        if std::fs::write(self.folder.join(format!("{}.{k}", self.me)), b"").is_err() {
            return false;
        }
        let theirs = self.folder.join(format!("{}.{k}", self.peer));
        let until = std::time::Instant::now() + std::time::Duration::from_secs_f64(self.wait.clamp(0.0, 60.0));
        while !theirs.exists() {
            if std::time::Instant::now() >= until {
                return false;
            }
            std::thread::sleep(std::time::Duration::from_micros(100));
        }
        true
    }
}

/// Bytes leaked per step by `crash_kind = "leak"` (1 MiB).
pub const LEAK_BYTES: usize = 1 << 20;

/// What `crash_time` does.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Crash {
    /// An invalid memory access (SIGSEGV).
    Segfault,
    /// `abort()` (SIGABRT).
    Abort,
    /// `exit(3)`.
    Exit,
    /// Never return from `fmi2DoStep`.
    Hang,
    /// Leak [`LEAK_BYTES`] per step.
    Leak,
}

impl Crash {
    fn parse(s: &str) -> Option<Crash> {
        Some(match s {
            "segfault" => Crash::Segfault,
            "abort" => Crash::Abort,
            "exit" => Crash::Exit,
            "hang" => Crash::Hang,
            "leak" => Crash::Leak,
            _ => return None,
        })
    }
}

/// Do what `kind` says, now.
fn crash(kind: Crash) {
    match kind {
        Crash::Segfault => {
            // A non-null, aligned address in the never-mapped first page.
            let p = 16usize as *mut u32;
            // SAFETY: deliberately unsound: this write is the segfault the isolation
            // tests need (a real invalid access, not a raised signal). Only reached
            // with `crash_kind = "segfault"` past `crash_time`.
            #[allow(unsafe_code)]
            unsafe {
                std::ptr::write_volatile(p, 1)
            };
        }
        Crash::Abort => std::process::abort(),
        Crash::Exit => std::process::exit(3),
        Crash::Hang => loop {
            std::thread::sleep(std::time::Duration::from_secs(1));
        },
        Crash::Leak => {
            // Written, so that the pages are resident; never freed.
            let v = vec![1u8; LEAK_BYTES];
            std::hint::black_box(v.leak());
        }
    }
}

fn armed(t: f64) -> bool {
    t >= 0.0
}

impl Unit for Faulty {
    fn spec() -> ModelSpec {
        let mut spec = ModelSpec::new(
            "test_faulty",
            env!("CARGO_CRATE_NAME"),
            "a unit that fails on purpose (test unit)",
            variables(),
        );
        spec.allow_non_finite_outputs = true;
        spec
    }

    fn new(store: &Store, _ctx: &mut Ctx) -> Result<Self, UnitError> {
        Ok(Faulty {
            error_time: store.real(ERROR_TIME),
            nan_time: store.real(NAN_TIME),
            discard_time: store.real(DISCARD_TIME),
            discard_max_step: store.real(DISCARD_MAX_STEP),
            terminate_time: store.real(TERMINATE_TIME),
            jump_time: store.real(JUMP_TIME),
            jump: store.real(JUMP),
            crash_time: store.real(CRASH_TIME),
            crash_kind: Crash::parse(store.string(CRASH_KIND)).ok_or_else(|| UnitError::Parameter {
                name: "crash_kind".into(),
                value: store.string(CRASH_KIND).into(),
                reason: "must be segfault, abort, exit, hang or leak".into(),
            })?,
            step_delay: store.real(STEP_DELAY),
            warn_time: store.real(WARN_TIME),
            gain: store.real(GAIN),
            offset: store.real(OFFSET),
            y: 0.0,
            nan: false,
            rendezvous: (!store.string(RENDEZVOUS).is_empty()).then(|| Rendezvous {
                folder: store.string(RENDEZVOUS).into(),
                me: store.string(RENDEZVOUS_SELF).into(),
                peer: store.string(RENDEZVOUS_PEER).into(),
                wait: store.real(RENDEZVOUS_WAIT),
            }),
            steps: 0,
            missed: 0,
        })
    }

    fn compute_outputs(
        &mut self,
        _time: f64,
        store: &mut Store,
        _ctx: &mut Ctx,
    ) -> Result<(), UnitError> {
        store.set_real(Y, if self.nan { f64::NAN } else { self.y });
        store.set_real(Z, self.gain * store.real(U) + self.offset);
        store.set_integer(RENDEZVOUS_MISSED, self.missed);
        Ok(())
    }

    fn do_step(
        &mut self,
        time: f64,
        h: f64,
        store: &mut Store,
        ctx: &mut Ctx,
    ) -> Result<StepOutcome, UnitError> {
        if let Some(r) = &self.rendezvous {
            if !r.meet(self.steps) {
                self.missed += 1;
            }
        }
        self.steps += 1;
        if self.step_delay > 0.0 {
            std::thread::sleep(std::time::Duration::from_secs_f64(self.step_delay.min(60.0)));
        }
        let end = time + h;
        // A small tolerance so that a step ending exactly on the time counts as reaching it.
        let reaches = |t: f64| armed(t) && end >= t - 1e-12 * t.abs().max(1.0);
        if armed(self.crash_time) && end > self.crash_time {
            crash(self.crash_kind);
        }
        if armed(self.error_time) && end > self.error_time {
            return Err(UnitError::Other(format!(
                "deliberate failure: error_time = {} s reached",
                self.error_time
            )));
        }
        if armed(self.discard_time) && end > self.discard_time && h > self.discard_max_step {
            return Ok(StepOutcome::Discard(format!(
                "step {h} s longer than discard_max_step = {} s",
                self.discard_max_step
            )));
        }
        self.y += h * (1.0 + store.real(U));
        if armed(self.jump_time) && time < self.jump_time && end >= self.jump_time {
            self.y += self.jump;
        }
        if armed(self.nan_time) && end >= self.nan_time {
            self.nan = true;
        }
        self.compute_outputs(end, store, ctx)?;
        if reaches(self.warn_time) {
            ctx.warn(format!("warn_time = {} s passed at t = {end} s", self.warn_time));
        }
        if reaches(self.terminate_time) {
            return Ok(StepOutcome::Terminate(format!(
                "terminate_time = {} s reached",
                self.terminate_time
            )));
        }
        Ok(StepOutcome::Completed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_export::testing::Harness;

    #[test]
    fn spec_is_valid() {
        fmu_export::testing::check_spec(&Faulty::spec()).unwrap();
    }

    #[test]
    fn a_leak_past_crash_time_steps_on_and_a_bad_kind_is_refused() {
        let mut h = Harness::<Faulty>::new(|s| {
            s.set_real(CRASH_TIME, 0.05);
            s.set_string(CRASH_KIND, "leak");
        })
        .unwrap();
        assert_eq!(h.step(0.1).unwrap(), StepOutcome::Completed);
        assert_eq!(h.store.real(Y), 0.1);
        assert!(Harness::<Faulty>::new(|s| s.set_string(CRASH_KIND, "melt")).is_err());
    }

    #[test]
    fn y_jumps_once_when_passing_jump_time() {
        // Definition in the module docs: y = t + jump after jump_time.
        let mut h = Harness::<Faulty>::new(|s| {
            s.set_real(JUMP_TIME, 0.15);
            s.set_real(JUMP, 2.0);
        })
        .unwrap();
        h.step(0.1).unwrap();
        assert_eq!(h.store.real(Y), 0.1);
        h.step(0.1).unwrap();
        assert!((h.store.real(Y) - 2.2).abs() < 1e-15);
        h.step(0.1).unwrap();
        assert!((h.store.real(Y) - 2.3).abs() < 1e-15);
    }

    #[test]
    fn fails_discards_and_goes_nan_as_configured() {
        // Expected behaviour is the parameter definition in the module docs.
        let mut h = Harness::<Faulty>::new(|s| {
            s.set_real(ERROR_TIME, 0.5);
            s.set_real(DISCARD_TIME, 0.2);
            s.set_real(DISCARD_MAX_STEP, 0.05);
            s.set_real(NAN_TIME, 0.3);
        })
        .unwrap();
        assert_eq!(h.step(0.1).unwrap(), StepOutcome::Completed);
        assert_eq!(h.store.real(Y), 0.1); // y = integral of 1 over 0.1 s
        assert_eq!(h.step(0.1).unwrap(), StepOutcome::Completed); // ends at 0.2, not past it
        assert!(matches!(h.step(0.1).unwrap(), StepOutcome::Discard(_)));
        assert_eq!(h.step(0.05).unwrap(), StepOutcome::Completed);
        assert!(h.store.real(Y).is_finite());
        h.step(0.05).unwrap();
        assert!(h.store.real(Y).is_nan()); // t = 0.3
        h.step(0.05).unwrap();
        h.step(0.05).unwrap();
        h.step(0.05).unwrap();
        h.step(0.05).unwrap(); // t = 0.5
        assert!(h.step(0.05).is_err());
    }
}
