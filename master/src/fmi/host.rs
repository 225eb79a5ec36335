//! The child's side of an isolated unit: the loop `cosim-host` runs. It
//! loads one FMU, instantiates it in its own process as the in-process
//! [`Unit`] of its kind (FMI 2.0 or 3.0 co-simulation or model exchange
//! with the master's integrator; so every call, every check and every FMU
//! state is exactly what an in-process unit would do), and answers the
//! master's requests ([`super::protocol`]) over stdin and stdout until stdin
//! ends. It serves any [`Unit`]: nothing here knows the kind.
//!
//! What keeps it honest and short-lived:
//! - the protocol's stdout is a private copy of fd 1, and fd 1 itself is
//!   pointed at stderr before the FMU is loaded, so whatever the FMU prints
//!   lands on the master's stderr and never in a reply;
//! - it asks for SIGKILL when its parent dies (`PR_SET_PDEATHSIG`) and checks
//!   that the parent is still the master that started it; end of file on stdin
//!   frees the instance and exits;
//! - SIGINT and SIGTERM are caught and ignored: a Ctrl-C in the terminal (sent
//!   to the whole process group) or a scheduler's SIGTERM is the master's to
//!   handle; the master then ends the run and closes the pipe.
//!
//! Architecture invariant: no `unsafe` here; never panics on a request (a
//! malformed or out-of-range request gets a failed reply); writes nothing but
//! replies to the protocol pipe.

#![deny(unsafe_code)]

use super::instance::{local_unit_with, CallError, CallStats, FailStatus};
use super::me::MeSettings;
use super::protocol::{self, Failed, FrameError, MeSpec, Payload, Reply, Request};
use super::unit::{Site, StepOptions, Unit};
use super::Fmu;
use std::io::Write;
use std::os::fd::AsFd;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The most FMU-state slots a host keeps (the master uses two or three).
const MAX_SLOTS: u32 = 1024;

/// `cosim-host --parent PID`: serve one isolated unit for the master `PID`.
pub fn main() -> ExitCode {
    main_with(std::env::args().skip(1).collect())
}

/// [`main`] with the arguments after the program name given: for a host
/// command whose process has more arguments of its own (the Python package's
/// `cosim-host`, a script run by the interpreter).
pub fn main_with(args: Vec<String>) -> ExitCode {
    let parent = match args.as_slice() {
        [flag, pid] if flag == "--parent" => pid.parse::<i32>().ok(),
        _ => None,
    };
    let Some(parent) = parent else {
        eprintln!("cosim-host: hosts one isolated FMU for `cosim` (`isolate = true`); cosim starts it as `cosim-host --parent PID`, with the requests on stdin");
        return ExitCode::from(2);
    };
    #[cfg(target_os = "linux")]
    {
        if let Err(e) = nix::sys::prctl::set_pdeathsig(nix::sys::signal::Signal::SIGKILL) {
            eprintln!("cosim-host: PR_SET_PDEATHSIG: {e} (the host ends when its pipe closes)");
        }
    }
    if nix::unistd::getppid().as_raw() != parent {
        // The master died before the death signal was armed.
        return ExitCode::from(1);
    }
    let ignored = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let _ = signal_hook::flag::register(sig, ignored.clone());
    }
    let out = match std::io::stdout().as_fd().try_clone_to_owned() {
        Ok(fd) => std::fs::File::from(fd),
        Err(e) => {
            eprintln!("cosim-host: cannot duplicate stdout: {e}");
            return ExitCode::from(1);
        }
    };
    if let Err(e) = nix::unistd::dup2_stdout(std::io::stderr()) {
        eprintln!("cosim-host: cannot point stdout at stderr: {e}");
        return ExitCode::from(1);
    }
    serve(&mut std::io::stdin().lock(), &mut std::io::BufWriter::new(out))
}

/// The hosted unit and the context of its calls.
struct Hosted {
    name: String,
    time: f64,
    stats: CallStats,
    unit: Box<dyn Unit>,
}

/// Load the FMU in `dir` and instantiate it as the master asked.
fn instantiate(dir: &std::path::Path, name: &str, echo_log: bool, me: Option<MeSpec>, options: StepOptions) -> Result<Hosted, Failed> {
    let fmu = Fmu::load(dir).map_err(|e| failed(&e.to_string()))?;
    let me = match me {
        None => None,
        Some(m) => Some(MeSettings {
            method: match crate::me::Method::parse(&m.method) {
                Some(method) => method,
                None => return Err(failed(&format!("unknown solver `{}`", m.method))),
            },
            rtol: m.rtol,
            atol: m.atol,
        }),
    };
    let unit = local_unit_with(fmu, name, echo_log, me, options).map_err(|messages| Failed { status: FailStatus::Error, messages })?;
    Ok(Hosted { name: name.into(), time: 0.0, stats: CallStats::default(), unit })
}

/// Answer requests from `input` on `output` until `input` ends.
pub fn serve(input: &mut impl std::io::Read, output: &mut impl Write) -> ExitCode {
    let mut buf = Vec::new();
    let mut out_buf = Vec::new();
    let mut inst: Option<Hosted> = None;
    // After a failed deferred request ([`Request::deferred`]): skip requests until the next waited-for one.
    let mut skipping = false;
    loop {
        match protocol::read_frame(input, &mut buf) {
            Ok(()) => {}
            Err(FrameError::Closed) => return ExitCode::SUCCESS,
            Err(FrameError::Broken(e)) => {
                eprintln!("cosim-host: {e}");
                return ExitCode::from(3);
            }
        }
        let reply = match protocol::decode::<Request>(&buf) {
            Err(e) => {
                eprintln!("cosim-host: {e}");
                return ExitCode::from(3);
            }
            Ok(Request::Instantiate { version, dir, name, echo_log, model_exchange, options }) => {
                let result = match &inst {
                    _ if version != protocol::PROTOCOL_VERSION => Err(failed(&format!(
                        "the master speaks protocol version {version}, this cosim-host {} (a host of another build: use the cosim-host built with this cosim)",
                        protocol::PROTOCOL_VERSION
                    ))),
                    Some(_) => Err(failed("the host has an instance already")),
                    None => instantiate(&dir, &name, echo_log, model_exchange, options).map(|h| {
                        inst = Some(h);
                        Payload::Done
                    }),
                };
                let logs = inst.as_ref().map(|i| i.unit.take_recent()).unwrap_or_default();
                Reply { result, logs }
            }
            Ok(req) if skipping => {
                // A deferred call failed: make no call until the master has heard of it.
                skipping = req.deferred();
                Reply { result: Err(failed("not made: an earlier call failed")), logs: vec![] }
            }
            Ok(req) => match inst.as_mut() {
                None => Reply { result: Err(failed("no instance: the first request must be Instantiate")), logs: vec![] },
                Some(i) => {
                    let deferred = req.deferred();
                    let result = call(i, req);
                    skipping = deferred && result.is_err();
                    Reply { result, logs: i.unit.take_recent() }
                }
            },
        };
        if protocol::write(output, &reply, &mut out_buf).is_err() {
            // The master is gone.
            return ExitCode::from(1);
        }
    }
}

fn failed(why: &str) -> Failed {
    Failed { status: FailStatus::Error, messages: vec![why.into()] }
}

fn same_len(a: usize, b: usize) -> Result<(), Failed> {
    if a == b {
        Ok(())
    } else {
        Err(failed(&format!("malformed request: {a} value references, {b} values")))
    }
}

/// Make one call on the hosted unit (the communication time kept as an
/// in-process `Instance` keeps it: the start time, then each step's start).
fn call(h: &mut Hosted, req: Request) -> Result<Payload, Failed> {
    let e = |e: CallError| Failed { status: e.status, messages: e.messages };
    let done = |r: Result<(), CallError>| r.map(|_| Payload::Done).map_err(e);
    match &req {
        Request::SetupExperiment { start, .. } => h.time = *start,
        Request::DoStep { t, .. } => h.time = *t,
        _ => {}
    }
    let s = &mut Site { name: &h.name, time: h.time, stats: &mut h.stats };
    let i = &mut h.unit;
    match req {
        Request::Instantiate { .. } => Err(failed("the host has an instance already")),
        Request::SetupExperiment { tolerance, start, stop } => done(i.setup_experiment(s, tolerance, start, stop)),
        Request::EnterInitializationMode => done(i.enter_initialization_mode(s)),
        Request::ExitInitializationMode => done(i.exit_initialization_mode(s)),
        Request::Terminate => done(i.terminate(s)),
        Request::GetReal(vrs) => {
            let mut out = vec![0.0; vrs.len()];
            i.get_real(s, &vrs, &mut out).map(|_| Payload::Reals(out)).map_err(e)
        }
        Request::GetInteger(vrs) => {
            let mut out = vec![0; vrs.len()];
            i.get_integer(s, &vrs, &mut out).map(|_| Payload::Integers(out)).map_err(e)
        }
        Request::GetBoolean(vrs) => {
            let mut out = vec![false; vrs.len()];
            i.get_boolean(s, &vrs, &mut out).map(|_| Payload::Booleans(out)).map_err(e)
        }
        Request::GetString(vrs) => {
            let mut out = vec![String::new(); vrs.len()];
            i.get_string(s, &vrs, &mut out).map(|_| Payload::Strings(out)).map_err(e)
        }
        Request::GetInt64(vrs) => {
            let mut out = vec![0; vrs.len()];
            i.get_int64(s, &vrs, &mut out).map(|_| Payload::Int64s(out)).map_err(e)
        }
        Request::GetUInt64(vrs) => {
            let mut out = vec![0; vrs.len()];
            i.get_uint64(s, &vrs, &mut out).map(|_| Payload::UInt64s(out)).map_err(e)
        }
        Request::GetBinary(vrs) => {
            let mut out = vec![Vec::new(); vrs.len()];
            i.get_binary(s, &vrs, &mut out).map(|_| Payload::Binaries(out)).map_err(e)
        }
        Request::SetInt64(vrs, v) => {
            same_len(vrs.len(), v.len())?;
            done(i.set_int64(s, &vrs, &v))
        }
        Request::SetUInt64(vrs, v) => {
            same_len(vrs.len(), v.len())?;
            done(i.set_uint64(s, &vrs, &v))
        }
        Request::SetBinary(vrs, v) => {
            same_len(vrs.len(), v.len())?;
            let v: Vec<&[u8]> = v.iter().map(|x| x.as_ref()).collect();
            done(i.set_binary(s, &vrs, &v))
        }
        Request::SetReal(vrs, v) => {
            same_len(vrs.len(), v.len())?;
            done(i.set_real(s, &vrs, &v))
        }
        Request::SetInteger(vrs, v) => {
            same_len(vrs.len(), v.len())?;
            done(i.set_integer(s, &vrs, &v))
        }
        Request::SetBoolean(vrs, v) => {
            same_len(vrs.len(), v.len())?;
            done(i.set_boolean(s, &vrs, &v))
        }
        Request::SetString(vrs, v) => {
            same_len(vrs.len(), v.len())?;
            let v: Vec<&str> = v.iter().map(|x| x.as_ref()).collect();
            done(i.set_string(s, &vrs, &v))
        }
        Request::SetRealInputDerivatives(vrs, orders, v) => {
            same_len(vrs.len(), orders.len())?;
            same_len(vrs.len(), v.len())?;
            done(i.set_real_input_derivatives(s, &vrs, &orders, &v))
        }
        Request::DirectionalDerivative(unknowns, knowns, seed) => {
            same_len(knowns.len(), seed.len())?;
            let mut out = vec![0.0; unknowns.len()];
            i.directional_derivative(s, &unknowns, &knowns, &seed, &mut out).map(|_| Payload::Reals(out)).map_err(e)
        }
        Request::DoStep { t, h: step } => i.do_step(s, t, step).map(|_| Payload::Stepped(i.early_return())).map_err(e),
        Request::Terminated => Ok(Payload::Flag(i.terminated(s))),
        Request::SaveState(slot) if slot < MAX_SLOTS => done(i.save_state(s, slot as usize)),
        Request::RestoreState(slot) if slot < MAX_SLOTS => done(i.restore_state(s, slot as usize)),
        Request::SaveState(slot) | Request::RestoreState(slot) => Err(failed(&format!("state slot {slot} out of range (at most {MAX_SLOTS})"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The host's reply to `Instantiate` of protocol `version` (an FMU folder
    /// that does not exist: only a version it speaks gets as far as loading it).
    fn reply_to_instantiate(version: u32) -> Reply {
        let req = Request::Instantiate {
            version,
            dir: "/nonexistent/cosim-host-test.fmu".into(),
            name: "u".into(),
            echo_log: false,
            model_exchange: None,
            options: StepOptions::default(),
        };
        let mut input = Vec::new();
        protocol::encode(&req, &mut input).unwrap();
        let mut output = Vec::new();
        assert_eq!(serve(&mut input.as_slice(), &mut output), ExitCode::SUCCESS);
        let mut frame = Vec::new();
        protocol::read_frame(&mut output.as_slice(), &mut frame).unwrap();
        protocol::decode(&frame).unwrap()
    }

    #[test]
    fn a_master_of_another_protocol_version_is_refused_naming_both() {
        let Err(f) = reply_to_instantiate(protocol::PROTOCOL_VERSION - 1).result else { panic!("instantiated") };
        assert!(f.messages[0].contains("protocol version 1, this cosim-host 2"), "{:?}", f.messages);
        // Its own version is taken: the failure is then the FMU folder's.
        let Err(f) = reply_to_instantiate(protocol::PROTOCOL_VERSION).result else { panic!("instantiated") };
        assert!(!f.messages.iter().any(|m| m.contains("protocol version")), "{:?}", f.messages);
    }
}
