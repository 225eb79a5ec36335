//! The master's side of an isolated unit (`isolate = true`, `--isolate-all`):
//! [`Remote`] is the [`Unit`] whose FMU runs in a child process, `cosim-host`
//! ([`super::host`]), which serves the same unit as in-process (FMI 2.0 or
//! 3.0 co-simulation, or FMI 2.0 model exchange integrated there). Every call
//! becomes one request and one reply over the child's stdin and stdout
//! ([`super::protocol`]); the `fmi2Set*` calls are sent without waiting
//! ([`Request::deferred`]) and answered with the next call that is waited
//! for. FMU states stay in the host, one per slot, so rollback works as
//! in-process. The master reads only the FMU's description; its library is
//! loaded in the host alone (a library that aborts while loading kills the
//! host, not the master). The call counts are those of the requests, under
//! the names the in-process unit of the same kind counts (a model-exchange
//! step is one `modelExchangeStep`: its FMU calls are made in the host; so
//! is an FMI 3.0 unit's event iteration, `fmi3EnterEventMode`,
//! `fmi3UpdateDiscreteStates` and `fmi3EnterStepMode`, made inside the
//! `DoStep` request and counted in the host). A `DoStep` reply carries the time
//! the unit returned early at ([`Unit::early_return`], no request of its own).
//!
//! When the host dies during a call (a segfault, an abort, `exit()` in the
//! FMU's code) the call returns a [`CallError`] with
//! [`FailStatus::Crashed`] (how it ended: the signal or the exit code); when a
//! call takes longer than the unit's `timeout_s`, the host is killed and the
//! call returns [`FailStatus::TimedOut`]: one deadline per call, for its
//! write (the pipe is non-blocking then, so a host that stops reading cannot
//! block the master), the replies of the deferred calls still pending and its
//! own reply. Every later call on the instance
//! fails at once with the same status, so the run ends as after any failed
//! call: partial results flushed, `summary.json` naming the unit and the cause.
//!
//! The host is the one the run options name (a program embedding the master,
//! such as the Python package, gives its own), else `$COSIM_HOST`, else
//! `cosim-host` beside the running executable, else one folder up (a test
//! binary in `target/*/deps/`): [`host_executable`].
//! It dies with the master: it exits on end of file on its stdin, and it asks
//! the kernel for SIGKILL when its parent ends (`PR_SET_PDEATHSIG`; Linux sends
//! that when the *thread* that started the host ends, which for `cosim run`
//! is the main thread).
//!
//! Architecture invariant: no `unsafe` and no FMU code here; never blocks
//! longer than the unit's `timeout_s` (when set) waiting for the host, and never
//! leaves a host running after the [`Remote`] is dropped.

#![deny(unsafe_code)]

use super::import::Fmu;
use super::instance::{CallError, FailStatus, HostExit, LogMessage};
use super::me::MeSettings;
use super::protocol::{self, FrameError, Payload, Reply, Request};
use super::md::VarRef;
use super::unit::{Site, StepOptions, Unit};
use nix::poll::PollFlags;
use std::borrow::Cow;
use std::io::{BufReader, Read, Write};
use std::os::fd::AsFd;
use std::path::PathBuf;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How long a host may take to exit after its pipe closed, before it is killed.
const REAP_GRACE: Duration = Duration::from_secs(5);

/// The host process of one isolated instance.
pub struct Remote {
    child: Child,
    to: Option<ChildStdin>,
    from: BufReader<ChildStdout>,
    /// Per call; `None` waits for ever (as an in-process call does).
    timeout: Option<Duration>,
    /// Set once the host is gone: every later call fails with this status.
    dead: Option<FailStatus>,
    /// Log messages forwarded from the host since the last `take_recent`.
    recent: Mutex<Vec<LogMessage>>,
    buf: Vec<u8>,
    /// Deferred requests sent but not yet answered: their call and time.
    pending: std::collections::VecDeque<(&'static str, f64)>,
    /// The call names of the unit's kind.
    names: &'static Names,
    /// Declared in the description (the host refuses an FMU that does not export what it declares).
    can_roll_back: bool,
    /// What the last `DoStep` reply said: the time the unit returned early at.
    early: Option<f64>,
}

/// A failed call, before it becomes a [`CallError`] (a deferred call's failure
/// carries that call's name and time).
struct Fail {
    call: &'static str,
    time: f64,
    status: FailStatus,
    messages: Vec<String>,
}

/// Where the host executable is: `configured` (the run options' host), else
/// `$COSIM_HOST`, else `cosim-host` beside the running executable or one folder up.
pub fn host_executable(configured: Option<&std::path::Path>) -> Result<PathBuf, String> {
    if let Some(p) = configured {
        return if p.is_file() { Ok(p.to_path_buf()) } else { Err(format!("isolation host {}: no such file", p.display())) };
    }
    if let Some(p) = std::env::var_os("COSIM_HOST") {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!("COSIM_HOST = {}: no such file", p.display()))
        };
    }
    let name = format!("cosim-host{}", std::env::consts::EXE_SUFFIX);
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate the running executable to find {name} beside it: {e} (set COSIM_HOST)"))?;
    let dir = exe.parent().map(PathBuf::from).unwrap_or_default();
    let candidates = [dir.join(&name), dir.parent().map(|d| d.join(&name)).unwrap_or_default()];
    candidates.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
        format!(
            "no {name} found (looked for {} and {}); build it with `cargo build --release -p cosim` or set COSIM_HOST to its path",
            candidates[0].display(),
            candidates[1].display()
        )
    })
}

/// The call names an in-process unit of the same kind counts for each request,
/// so that an isolated unit's call counts read like an in-process one's; a
/// name marked `false` is not counted (the in-process unit makes no FMU call
/// for it: FMI 3.0 keeps the experiment for `fmi3EnterInitializationMode`,
/// the model-exchange wrapper keeps the input derivatives).
struct Names {
    setup: (&'static str, bool),
    enter: &'static str,
    exit: &'static str,
    terminate: &'static str,
    get: [&'static str; 4],
    set: [&'static str; 4],
    input_derivatives: (&'static str, bool),
    directional: &'static str,
    step: &'static str,
    terminated: (&'static str, bool),
    save: &'static str,
    restore: &'static str,
}

const FMI2: Names = Names {
    setup: ("fmi2SetupExperiment", true),
    enter: "fmi2EnterInitializationMode",
    exit: "fmi2ExitInitializationMode",
    terminate: "fmi2Terminate",
    get: ["fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString"],
    set: ["fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString"],
    input_derivatives: ("fmi2SetRealInputDerivatives", true),
    directional: "fmi2GetDirectionalDerivative",
    step: "fmi2DoStep",
    terminated: ("fmi2GetBooleanStatus", true),
    save: "fmi2GetFMUstate",
    restore: "fmi2SetFMUstate",
};

const FMI2_ME: Names = Names {
    input_derivatives: ("fmi2SetRealInputDerivatives", false),
    // One step of the master's integrator, in the host (its FMU calls are counted there).
    step: "modelExchangeStep",
    terminated: ("fmi2GetBooleanStatus", false),
    ..FMI2
};

const FMI3: Names = Names {
    setup: ("fmi3EnterInitializationMode", false),
    enter: "fmi3EnterInitializationMode",
    exit: "fmi3ExitInitializationMode",
    terminate: "fmi3Terminate",
    get: ["fmi3GetFloat64", "fmi3GetInt32", "fmi3GetBoolean", "fmi3GetString"],
    set: ["fmi3SetFloat64", "fmi3SetInt32", "fmi3SetBoolean", "fmi3SetString"],
    input_derivatives: ("fmi3IntermediateUpdate", true),
    directional: "fmi3GetDirectionalDerivative",
    step: "fmi3DoStep",
    terminated: ("fmi3DoStep", false),
    save: "fmi3GetFMUState",
    restore: "fmi3SetFMUState",
};

const FMI3_ME: Names = Names {
    input_derivatives: ("fmi3IntermediateUpdate", false),
    step: "modelExchangeStep",
    terminated: ("fmi3DoStep", false),
    ..FMI3
};

impl Remote {
    /// Start a host, load the FMU in it from its unpacked folder and
    /// instantiate it (with `me`, as a model-exchange unit integrated in the
    /// host). Only the FMU's description is read here. `Err`: what the
    /// instantiation error should say.
    pub fn spawn(
        fmu: &Fmu,
        name: &str,
        echo_log: bool,
        timeout: Option<Duration>,
        me: Option<MeSettings>,
        options: StepOptions,
        host: Option<&std::path::Path>,
    ) -> Result<Remote, Vec<String>> {
        let exe = host_executable(host).map_err(|e| vec![e])?;
        let mut child = Command::new(&exe)
            .arg("--parent")
            .arg(std::process::id().to_string())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| vec![format!("cannot start the host process {}: {e}", exe.display())])?;
        let (Some(to), Some(from)) = (child.stdin.take(), child.stdout.take()) else {
            let _ = child.kill();
            let _ = child.wait();
            return Err(vec!["the host process has no pipes".into()]);
        };
        if timeout.is_some() {
            // Writes wait for the pipe by `poll` with the call's deadline.
            if let Err(e) = set_nonblocking(&to) {
                let _ = child.kill();
                let _ = child.wait();
                return Err(vec![format!("cannot make the pipe to the host non-blocking: {e}")]);
            }
        }
        let (names, can_roll_back) = match (&me, fmu.md.is_fmi3()) {
            (Some(_), false) => (&FMI2_ME, fmu.me_can_roll_back()),
            (Some(_), true) => (&FMI3_ME, fmu.me_can_roll_back()),
            (None, true) => (&FMI3, fmu.can_roll_back()),
            (None, false) => (&FMI2, fmu.can_roll_back()),
        };
        let mut r = Remote {
            child,
            to: Some(to),
            from: BufReader::new(from),
            timeout,
            dead: None,
            recent: Mutex::new(Vec::new()),
            buf: Vec::new(),
            pending: Default::default(),
            names,
            can_roll_back,
            early: None,
        };
        let model_exchange = me.map(|m| protocol::MeSpec { method: m.method.name().into(), rtol: m.rtol, atol: m.atol });
        let req = Request::Instantiate { version: protocol::PROTOCOL_VERSION, dir: fmu.dir.clone(), name: name.into(), echo_log, model_exchange, options };
        let deadline = r.deadline();
        match r.exchange(&req, deadline) {
            Ok(Reply { result: Ok(_), logs }) => {
                r.push_logs(logs);
                Ok(r)
            }
            Ok(Reply { result: Err(f), .. }) => Err(f.messages),
            Err(status) => Err(vec![format!("in its host process: {}", crash_text(status))]),
        }
    }

    /// The host's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// When a call started now must be done (`None`: no `timeout_s`).
    fn deadline(&self) -> Option<Instant> {
        self.timeout.map(|t| Instant::now() + t)
    }

    /// Make `call` in the host. Counts the call and its time in `s` (the
    /// round trip; for a deferred `fmi2Set*`, [`Request::deferred`], the write:
    /// its reply is read with the next waited-for call's, which reports its
    /// failure) unless `counted` is false. The whole call, the write, the
    /// replies still pending and its own reply, must be done within `timeout_s`.
    fn call(&mut self, s: &mut Site, req: &Request, (call, counted): (&'static str, bool)) -> Result<Payload, CallError> {
        let started = Instant::now();
        let r = self.round_trip(req, call, s.time, self.timeout.map(|t| started + t));
        if counted {
            s.stats.record(call, Some(started.elapsed()));
        }
        r.map_err(|f| CallError { instance: s.name.into(), call: f.call, status: f.status, time: f.time, messages: f.messages })
    }

    /// A waited-for call whose reply carries nothing.
    fn done(&mut self, s: &mut Site, req: &Request, call: &'static str) -> Result<(), CallError> {
        self.call(s, req, (call, true)).map(drop)
    }

    /// A waited-for call whose reply carries values: `pick` takes them out of
    /// the payload (`None`: another kind of reply), one per element of `out`.
    fn fetch<T>(&mut self, s: &mut Site, req: &Request, call: &'static str, out: &mut [T], pick: fn(Payload) -> Option<Vec<T>>) -> Result<(), CallError> {
        match pick(self.call(s, req, (call, true))?) {
            Some(v) if v.len() == out.len() => {
                for (o, x) in out.iter_mut().zip(v) {
                    *o = x;
                }
                Ok(())
            }
            _ => Err(Remote::unexpected(s, call)),
        }
    }

    /// A remote call's payload was of another kind than asked for.
    fn unexpected(s: &Site, call: &'static str) -> CallError {
        CallError {
            instance: s.name.into(),
            call,
            status: FailStatus::Crashed(HostExit::Broken),
            time: s.time,
            messages: vec!["the host process answered with the wrong kind of reply".into()],
        }
    }

    fn round_trip(&mut self, req: &Request, call: &'static str, time: f64, deadline: Option<Instant>) -> Result<Payload, Fail> {
        let lost = |me: &Self, call, time, status| Fail { call, time, status, messages: me.take_recent().into_iter().map(|m| m.message).collect() };
        if let Some(s) = self.dead {
            return Err(Fail { call, time, status: s, messages: vec![] });
        }
        if let Err(s) = self.send(req, deadline) {
            // The host closed its stdin (it is exiting or gone), or stopped reading
            // past the deadline: blame the oldest unanswered call.
            let (c, t) = self.pending.front().copied().unwrap_or((call, time));
            self.pending.clear();
            return Err(lost(self, c, t, s));
        }
        if req.deferred() {
            self.pending.push_back((call, time));
            return Ok(Payload::Done);
        }
        let mut first: Option<Fail> = None;
        while let Some((c, t)) = self.pending.pop_front() {
            match self.receive(deadline) {
                Ok(Reply { result: Ok(_), logs }) => self.push_logs(logs),
                Ok(Reply { result: Err(f), .. }) => {
                    first.get_or_insert(Fail { call: c, time: t, status: f.status, messages: f.messages });
                }
                Err(s) => {
                    self.pending.clear();
                    return Err(lost(self, c, t, s));
                }
            }
        }
        match self.receive(deadline) {
            Ok(Reply { result: Ok(p), logs }) => {
                self.push_logs(logs);
                first.map_or(Ok(p), Err)
            }
            Ok(Reply { result: Err(f), .. }) => Err(first.unwrap_or(Fail { call, time, status: f.status, messages: f.messages })),
            Err(s) => Err(lost(self, call, time, s)),
        }
    }

    /// The messages forwarded since the last call of this function.
    pub fn take_recent(&self) -> Vec<LogMessage> {
        self.recent.lock().map(|mut m| std::mem::take(&mut *m)).unwrap_or_default()
    }

    fn push_logs(&self, logs: Vec<LogMessage>) {
        if logs.is_empty() {
            return;
        }
        if let Ok(mut r) = self.recent.lock() {
            r.extend(logs);
            let n = r.len();
            if n > 64 {
                r.drain(..n - 64);
            }
        }
    }

    /// One request and its reply (the first request, `Instantiate`, nothing pending).
    fn exchange(&mut self, req: &Request, deadline: Option<Instant>) -> Result<Reply, FailStatus> {
        self.send(req, deadline)?;
        self.receive(deadline)
    }

    /// Write one request, by `deadline` (the pipe is non-blocking then);
    /// `Err`: the host is gone, or was killed for not reading in time.
    fn send(&mut self, req: &Request, deadline: Option<Instant>) -> Result<(), FailStatus> {
        let Some(to) = self.to.as_mut() else {
            return Err(self.reap());
        };
        if protocol::encode(req, &mut self.buf).is_err() {
            return Err(self.kill(FailStatus::Crashed(HostExit::Broken)));
        }
        let mut off = 0;
        let written = loop {
            if off == self.buf.len() {
                break Ok(());
            }
            match to.write(&self.buf[off..]) {
                Ok(0) => break Err(ReadFail::Frame(FrameError::Closed)),
                Ok(n) => off += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => match deadline {
                    Some(d) => {
                        if let Err(f) = wait_ready(to, PollFlags::POLLOUT, d) {
                            break Err(f);
                        }
                    }
                    None => break Err(ReadFail::Frame(FrameError::Broken(e.to_string()))),
                },
                Err(_) => break Err(ReadFail::Frame(FrameError::Closed)),
            }
        };
        match written {
            Ok(()) => Ok(()),
            Err(ReadFail::TimedOut) => Err(self.timed_out()),
            Err(_) => Err(self.reap()),
        }
    }

    /// Read one reply, by `deadline`; `Err`: the host is gone (or was killed), and why.
    fn receive(&mut self, deadline: Option<Instant>) -> Result<Reply, FailStatus> {
        let mut header = [0u8; 4];
        let got = self.read_exact(&mut header, deadline).and_then(|_| {
            let n = protocol::frame_len(header).map_err(ReadFail::Frame)?;
            let mut body = std::mem::take(&mut self.buf);
            body.clear();
            body.resize(n, 0);
            let r = self.read_exact(&mut body, deadline);
            self.buf = body;
            r
        });
        match got {
            Ok(()) => match protocol::decode::<Reply>(&self.buf) {
                Ok(reply) => Ok(reply),
                Err(_) => Err(self.kill(FailStatus::Crashed(HostExit::Broken))),
            },
            Err(ReadFail::Frame(FrameError::Closed)) => Err(self.reap()),
            Err(ReadFail::Frame(FrameError::Broken(_))) => Err(self.kill(FailStatus::Crashed(HostExit::Broken))),
            Err(ReadFail::TimedOut) => Err(self.timed_out()),
        }
    }

    /// The call's deadline passed: kill the host.
    fn timed_out(&mut self) -> FailStatus {
        let ms = self.timeout.map(|t| t.as_millis() as u64).unwrap_or(0);
        self.kill(FailStatus::TimedOut { timeout_ms: ms })
    }

    /// Fill `buf` from the host's stdout, waiting at most until `deadline`.
    fn read_exact(&mut self, buf: &mut [u8], deadline: Option<Instant>) -> Result<(), ReadFail> {
        let mut got = 0;
        while got < buf.len() {
            if let Some(d) = deadline {
                if self.from.buffer().is_empty() {
                    wait_ready(self.from.get_ref(), PollFlags::POLLIN, d)?;
                }
            }
            match self.from.read(&mut buf[got..]) {
                Ok(0) => return Err(ReadFail::Frame(FrameError::Closed)),
                Ok(n) => got += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(ReadFail::Frame(FrameError::Broken(e.to_string()))),
            }
        }
        Ok(())
    }

    /// The host closed its pipe: wait for it to end (killing it after
    /// [`REAP_GRACE`]) and say how it ended.
    fn reap(&mut self) -> FailStatus {
        if let Some(s) = self.dead {
            return s;
        }
        let limit = Instant::now() + REAP_GRACE;
        let exit = loop {
            match self.child.try_wait() {
                Ok(Some(st)) => break exit_of(st),
                Ok(None) if Instant::now() < limit => std::thread::sleep(Duration::from_millis(1)),
                Ok(None) => {
                    let _ = self.child.kill();
                    break self.child.wait().map(exit_of).unwrap_or(HostExit::Broken);
                }
                Err(_) => break HostExit::Broken,
            }
        };
        let s = FailStatus::Crashed(exit);
        self.dead = Some(s);
        self.to = None;
        s
    }

    /// Kill the host (a timeout, or a broken reply) and remember why.
    fn kill(&mut self, why: FailStatus) -> FailStatus {
        let _ = self.child.kill();
        let _ = self.child.wait();
        self.dead = Some(why);
        self.to = None;
        why
    }
}

/// A unit in its host: every call one request (the sets deferred), its
/// payload checked to be of the kind asked for.
impl Unit for Remote {
    fn setup_experiment(&mut self, s: &mut Site, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Result<(), CallError> {
        self.call(s, &Request::SetupExperiment { tolerance, start, stop }, self.names.setup).map(drop)
    }
    fn enter_initialization_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.done(s, &Request::EnterInitializationMode, self.names.enter)
    }
    fn exit_initialization_mode(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.done(s, &Request::ExitInitializationMode, self.names.exit)
    }
    fn terminate(&mut self, s: &mut Site) -> Result<(), CallError> {
        self.done(s, &Request::Terminate, self.names.terminate)
    }
    fn get_real(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [f64]) -> Result<(), CallError> {
        let call = self.names.get[0];
        self.fetch(s, &Request::GetReal(Cow::Borrowed(vrs)), call, out, |p| if let Payload::Reals(v) = p { Some(v) } else { None })
    }
    fn get_integer(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [i32]) -> Result<(), CallError> {
        let call = self.names.get[1];
        self.fetch(s, &Request::GetInteger(Cow::Borrowed(vrs)), call, out, |p| if let Payload::Integers(v) = p { Some(v) } else { None })
    }
    fn get_boolean(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [bool]) -> Result<(), CallError> {
        let call = self.names.get[2];
        self.fetch(s, &Request::GetBoolean(Cow::Borrowed(vrs)), call, out, |p| if let Payload::Booleans(v) = p { Some(v) } else { None })
    }
    fn get_string(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [String]) -> Result<(), CallError> {
        let call = self.names.get[3];
        self.fetch(s, &Request::GetString(Cow::Borrowed(vrs)), call, out, |p| if let Payload::Strings(v) = p { Some(v) } else { None })
    }
    fn set_real(&mut self, s: &mut Site, vrs: &[VarRef], values: &[f64]) -> Result<(), CallError> {
        self.done(s, &Request::SetReal(Cow::Borrowed(vrs), Cow::Borrowed(values)), self.names.set[0])
    }
    fn set_integer(&mut self, s: &mut Site, vrs: &[VarRef], values: &[i32]) -> Result<(), CallError> {
        self.done(s, &Request::SetInteger(Cow::Borrowed(vrs), Cow::Borrowed(values)), self.names.set[1])
    }
    fn set_boolean(&mut self, s: &mut Site, vrs: &[VarRef], values: &[bool]) -> Result<(), CallError> {
        self.done(s, &Request::SetBoolean(Cow::Borrowed(vrs), Cow::Borrowed(values)), self.names.set[2])
    }
    fn set_string(&mut self, s: &mut Site, vrs: &[VarRef], values: &[&str]) -> Result<(), CallError> {
        let req = Request::SetString(Cow::Borrowed(vrs), values.iter().map(|v| Cow::Borrowed(*v)).collect());
        self.done(s, &req, self.names.set[3])
    }
    // The FMI 3.0-only types (an FMI 2.0 unit's host refuses them).
    fn get_int64(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [i64]) -> Result<(), CallError> {
        self.fetch(s, &Request::GetInt64(Cow::Borrowed(vrs)), "fmi3GetInt64", out, |p| if let Payload::Int64s(v) = p { Some(v) } else { None })
    }
    fn get_uint64(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [u64]) -> Result<(), CallError> {
        self.fetch(s, &Request::GetUInt64(Cow::Borrowed(vrs)), "fmi3GetUInt64", out, |p| if let Payload::UInt64s(v) = p { Some(v) } else { None })
    }
    fn get_binary(&mut self, s: &mut Site, vrs: &[VarRef], out: &mut [Vec<u8>]) -> Result<(), CallError> {
        self.fetch(s, &Request::GetBinary(Cow::Borrowed(vrs)), "fmi3GetBinary", out, |p| if let Payload::Binaries(v) = p { Some(v) } else { None })
    }
    fn set_int64(&mut self, s: &mut Site, vrs: &[VarRef], values: &[i64]) -> Result<(), CallError> {
        self.done(s, &Request::SetInt64(Cow::Borrowed(vrs), Cow::Borrowed(values)), "fmi3SetInt64")
    }
    fn set_uint64(&mut self, s: &mut Site, vrs: &[VarRef], values: &[u64]) -> Result<(), CallError> {
        self.done(s, &Request::SetUInt64(Cow::Borrowed(vrs), Cow::Borrowed(values)), "fmi3SetUInt64")
    }
    fn set_binary(&mut self, s: &mut Site, vrs: &[VarRef], values: &[&[u8]]) -> Result<(), CallError> {
        let req = Request::SetBinary(Cow::Borrowed(vrs), values.iter().map(|v| Cow::Borrowed(*v)).collect());
        self.done(s, &req, "fmi3SetBinary")
    }
    fn set_real_input_derivatives(&mut self, s: &mut Site, vrs: &[VarRef], orders: &[i32], values: &[f64]) -> Result<(), CallError> {
        let req = Request::SetRealInputDerivatives(Cow::Borrowed(vrs), Cow::Borrowed(orders), Cow::Borrowed(values));
        self.call(s, &req, self.names.input_derivatives).map(drop)
    }
    fn directional_derivative(&mut self, s: &mut Site, unknowns: &[VarRef], knowns: &[VarRef], seed: &[f64], out: &mut [f64]) -> Result<(), CallError> {
        let call = self.names.directional;
        let req = Request::DirectionalDerivative(Cow::Borrowed(unknowns), Cow::Borrowed(knowns), Cow::Borrowed(seed));
        self.fetch(s, &req, call, out, |p| if let Payload::Reals(v) = p { Some(v) } else { None })
    }
    fn do_step(&mut self, s: &mut Site, t: f64, h: f64) -> Result<(), CallError> {
        self.early = None;
        match self.call(s, &Request::DoStep { t, h }, (self.names.step, true))? {
            Payload::Stepped(early) => {
                self.early = early;
                Ok(())
            }
            _ => Err(Remote::unexpected(s, self.names.step)),
        }
    }
    fn early_return(&self) -> Option<f64> {
        self.early
    }
    fn terminated(&mut self, s: &mut Site) -> bool {
        matches!(self.call(s, &Request::Terminated, self.names.terminated), Ok(Payload::Flag(true)))
    }
    fn save_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError> {
        let slot = u32::try_from(slot).unwrap_or(u32::MAX);
        self.done(s, &Request::SaveState(slot), self.names.save)
    }
    fn restore_state(&mut self, s: &mut Site, slot: usize) -> Result<(), CallError> {
        let slot = u32::try_from(slot).unwrap_or(u32::MAX);
        self.done(s, &Request::RestoreState(slot), self.names.restore)
    }
    fn free_states(&mut self) {
        // The host frees them with the instance when its pipe closes.
    }
    fn can_roll_back(&self) -> bool {
        self.can_roll_back
    }
    fn take_recent(&self) -> Vec<LogMessage> {
        Remote::take_recent(self)
    }
    fn host_pid(&self) -> Option<u32> {
        Some(self.pid())
    }
}

impl Drop for Remote {
    fn drop(&mut self) {
        if self.dead.is_some() {
            return;
        }
        // End of file on its stdin: the host frees the instance and exits.
        self.to = None;
        let limit = Instant::now() + self.timeout.unwrap_or(REAP_GRACE).max(REAP_GRACE);
        loop {
            match self.child.try_wait() {
                Ok(Some(_)) => return,
                Ok(None) if Instant::now() < limit => std::thread::sleep(Duration::from_millis(1)),
                _ => break,
            }
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

enum ReadFail {
    Frame(FrameError),
    TimedOut,
}

/// Make the write end of the pipe non-blocking (its writes then wait by [`wait_ready`]).
fn set_nonblocking(fd: &impl AsFd) -> nix::Result<()> {
    use nix::fcntl::{fcntl, FcntlArg, OFlag};
    let flags = OFlag::from_bits_truncate(fcntl(fd, FcntlArg::F_GETFL)?);
    fcntl(fd, FcntlArg::F_SETFL(flags | OFlag::O_NONBLOCK)).map(drop)
}

/// Wait until `fd` is ready for `what` (reading or writing), at most until `deadline`.
fn wait_ready(fd: &impl AsFd, what: PollFlags, deadline: Instant) -> Result<(), ReadFail> {
    use nix::poll::{poll, PollFd, PollTimeout};
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(ReadFail::TimedOut);
        }
        // Round up, so that a wait never ends before the deadline.
        let ms = left.as_millis().saturating_add(1);
        let t = PollTimeout::try_from(ms.min(i32::MAX as u128)).unwrap_or(PollTimeout::MAX);
        let mut fds = [PollFd::new(fd.as_fd(), what)];
        match poll(&mut fds, t) {
            Ok(0) => continue,
            // Ready, or hung up (the read or write then sees the end).
            Ok(_) => return Ok(()),
            Err(nix::errno::Errno::EINTR) => continue,
            Err(e) => return Err(ReadFail::Frame(FrameError::Broken(e.to_string()))),
        }
    }
}

fn exit_of(st: std::process::ExitStatus) -> HostExit {
    use std::os::unix::process::ExitStatusExt;
    match (st.signal(), st.code()) {
        (Some(s), _) => HostExit::Signal(s),
        (None, Some(c)) => HostExit::Code(c),
        (None, None) => HostExit::Broken,
    }
}

/// "killed by SIGSEGV (signal 11)", "did not answer within 2 s", ...
pub(crate) fn crash_text(s: FailStatus) -> String {
    match s {
        FailStatus::Crashed(e) => e.to_string(),
        FailStatus::TimedOut { timeout_ms } => format!("no answer within timeout_s = {} s (killed)", timeout_ms as f64 / 1000.0),
        other => format!("{other:?}"),
    }
}
