//! The master's side of an isolated unit (`isolate = true`, `--isolate-all`):
//! the FMU runs in a child process, `cosim-host` ([`super::host`]), and every
//! call on the [`super::Instance`] becomes one request and one reply over the
//! child's stdin and stdout ([`super::protocol`]); the `fmi2Set*` calls are
//! sent without waiting ([`Request::deferred`]) and answered with the next
//! call that is waited for. FMU states stay in the host, one per slot, so
//! rollback works as in-process.
//!
//! When the host dies during a call (a segfault, an abort, `exit()` in the
//! FMU's code) the call returns a [`CallError`] with
//! [`FailStatus::Crashed`] (how it ended: the signal or the exit code); when a
//! call takes longer than the unit's `timeout_s`, the host is killed and the
//! call returns [`FailStatus::TimedOut`]. Every later call on the instance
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

use super::instance::{CallError, CallStats, FailStatus, HostExit, LogMessage};
use super::protocol::{self, FrameError, Payload, Reply, Request};
use std::io::{BufReader, Read};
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

impl Remote {
    /// Start a host, load the FMU in it from its unpacked folder `dir` and
    /// instantiate it. `Err`: what the instantiation error should say.
    pub fn spawn(dir: &std::path::Path, name: &str, echo_log: bool, timeout: Option<Duration>, host: Option<&std::path::Path>) -> Result<Remote, Vec<String>> {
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
        let mut r = Remote {
            child,
            to: Some(to),
            from: BufReader::new(from),
            timeout,
            dead: None,
            recent: Mutex::new(Vec::new()),
            buf: Vec::new(),
            pending: Default::default(),
        };
        let req = Request::Instantiate { dir: dir.to_path_buf(), name: name.into(), echo_log };
        match r.exchange(&req) {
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

    /// Make `call` in the host. Counts the call and its time in `stats` (the
    /// round trip; for a deferred `fmi2Set*`, [`Request::deferred`], the write:
    /// its reply is read with the next waited-for call's, which reports its failure).
    pub fn call(
        &mut self,
        req: &Request,
        call: &'static str,
        instance: &str,
        time: f64,
        stats: &mut CallStats,
    ) -> Result<Payload, CallError> {
        let started = Instant::now();
        let r = self.round_trip(req, call, time);
        stats.record(call, started.elapsed());
        r.map_err(|f| CallError { instance: instance.into(), call: f.call, status: f.status, time: f.time, messages: f.messages })
    }

    fn round_trip(&mut self, req: &Request, call: &'static str, time: f64) -> Result<Payload, Fail> {
        let lost = |me: &Self, call, time, status| Fail { call, time, status, messages: me.take_recent().into_iter().map(|m| m.message).collect() };
        if let Some(s) = self.dead {
            return Err(Fail { call, time, status: s, messages: vec![] });
        }
        if self.send(req).is_err() {
            // The host closed its stdin: it is exiting or gone (blame the oldest unanswered call).
            let (c, t) = self.pending.front().copied().unwrap_or((call, time));
            self.pending.clear();
            let s = self.reap();
            return Err(lost(self, c, t, s));
        }
        if req.deferred() {
            self.pending.push_back((call, time));
            return Ok(Payload::Done);
        }
        let mut first: Option<Fail> = None;
        while let Some((c, t)) = self.pending.pop_front() {
            match self.receive() {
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
        match self.receive() {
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
    fn exchange(&mut self, req: &Request) -> Result<Reply, FailStatus> {
        if self.send(req).is_err() {
            return Err(self.reap());
        }
        self.receive()
    }

    /// Write one request.
    fn send(&mut self, req: &Request) -> Result<(), String> {
        match self.to.as_mut() {
            Some(to) => protocol::write(to, req, &mut self.buf),
            None => Err("pipe closed".into()),
        }
    }

    /// Read one reply, waiting at most `timeout` for it; `Err`: the host is
    /// gone (or was killed), and why.
    fn receive(&mut self) -> Result<Reply, FailStatus> {
        let deadline = self.timeout.map(|t| Instant::now() + t);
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
            Err(ReadFail::TimedOut) => {
                let ms = self.timeout.map(|t| t.as_millis() as u64).unwrap_or(0);
                Err(self.kill(FailStatus::TimedOut { timeout_ms: ms }))
            }
        }
    }

    /// Fill `buf` from the host's stdout, waiting at most until `deadline`.
    fn read_exact(&mut self, buf: &mut [u8], deadline: Option<Instant>) -> Result<(), ReadFail> {
        let mut got = 0;
        while got < buf.len() {
            if let Some(d) = deadline {
                if self.from.buffer().is_empty() {
                    wait_readable(self.from.get_ref(), d)?;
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

fn wait_readable(fd: &impl AsFd, deadline: Instant) -> Result<(), ReadFail> {
    use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(ReadFail::TimedOut);
        }
        // Round up, so that a wait never ends before the deadline.
        let ms = left.as_millis().saturating_add(1);
        let t = PollTimeout::try_from(ms.min(i32::MAX as u128)).unwrap_or(PollTimeout::MAX);
        let mut fds = [PollFd::new(fd.as_fd(), PollFlags::POLLIN)];
        match poll(&mut fds, t) {
            Ok(0) => continue,
            // Readable, or hung up (the read then sees the end of file).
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
