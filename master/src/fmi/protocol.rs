//! The messages between the master and `cosim-host`, the child process that
//! hosts an isolated unit ([`super::remote`] is the master's side,
//! [`super::host`] the child's), and their framing on the pipes.
//!
//! One [`Request`] per FMI call the master makes on an instance, answered by
//! one [`Reply`] (the call's result and what the unit logged during it). A
//! frame is a 4-byte little-endian length, then that many bytes of the
//! message in `postcard` (the serde codec the FMU states already use; `f64`
//! travels as its 8 bytes, so values cross bit for bit).
//!
//! Architecture invariant: plain data and framing; nothing here calls an FMU,
//! spawns a process or decides anything about a run.

#![deny(unsafe_code)]

use super::instance::{FailStatus, LogMessage};
use super::md::VarRef;
use super::unit::StepOptions;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::io::{Read, Write};
use std::path::PathBuf;

/// The version of these messages, sent with [`Request::Instantiate`]; a host
/// of another version refuses the instance (a `cosim-host` left from another
/// build). 2: variables are [`VarRef`]s (the FMU's value reference and an
/// array element's offset), no longer value references of the master's own.
pub const PROTOCOL_VERSION: u32 = 2;

/// The largest frame either side accepts (a larger length is a broken peer).
pub const MAX_FRAME: usize = 1 << 30;

/// One call on the hosted instance. Borrowed slices on the master's side
/// (nothing copied before encoding), owned on the host's.
#[derive(Debug, Serialize, Deserialize)]
pub enum Request<'a> {
    /// The first message: load the FMU from its unpacked folder and instantiate it
    /// (FMI 2.0 or 3.0 co-simulation, or FMI 2.0 model exchange).
    Instantiate {
        /// The master's [`PROTOCOL_VERSION`].
        version: u32,
        /// The unpacked FMU folder.
        dir: PathBuf,
        /// The instance name.
        name: String,
        /// Echo every log message to stderr (the host shares the master's stderr).
        echo_log: bool,
        /// A model-exchange unit's solver settings (`None`: co-simulation).
        model_exchange: Option<MeSpec>,
        /// An FMI 3.0 co-simulation unit's event mode and early return.
        options: StepOptions,
    },
    /// `fmi2SetupExperiment`.
    SetupExperiment {
        /// Relative tolerance, if any.
        tolerance: Option<f64>,
        /// Start time, s.
        start: f64,
        /// Stop time, s, if any.
        stop: Option<f64>,
    },
    /// `fmi2EnterInitializationMode`.
    EnterInitializationMode,
    /// `fmi2ExitInitializationMode`.
    ExitInitializationMode,
    /// `fmi2Terminate`.
    Terminate,
    /// `fmi2GetReal` of these value references.
    GetReal(Cow<'a, [VarRef]>),
    /// `fmi2GetInteger`.
    GetInteger(Cow<'a, [VarRef]>),
    /// `fmi2GetBoolean`.
    GetBoolean(Cow<'a, [VarRef]>),
    /// `fmi2GetString`.
    GetString(Cow<'a, [VarRef]>),
    /// `fmi3GetInt64` / `fmi3GetUInt32` (as `i64`).
    GetInt64(Cow<'a, [VarRef]>),
    /// `fmi3GetUInt64`.
    GetUInt64(Cow<'a, [VarRef]>),
    /// `fmi3GetBinary`.
    GetBinary(Cow<'a, [VarRef]>),
    /// `fmi2SetReal`.
    SetReal(Cow<'a, [VarRef]>, Cow<'a, [f64]>),
    /// `fmi2SetInteger`.
    SetInteger(Cow<'a, [VarRef]>, Cow<'a, [i32]>),
    /// `fmi2SetBoolean`.
    SetBoolean(Cow<'a, [VarRef]>, Cow<'a, [bool]>),
    /// `fmi2SetString`.
    SetString(Cow<'a, [VarRef]>, Vec<Cow<'a, str>>),
    /// `fmi3SetInt64` / `fmi3SetUInt32`.
    SetInt64(Cow<'a, [VarRef]>, Cow<'a, [i64]>),
    /// `fmi3SetUInt64`.
    SetUInt64(Cow<'a, [VarRef]>, Cow<'a, [u64]>),
    /// `fmi3SetBinary`.
    SetBinary(Cow<'a, [VarRef]>, Vec<Cow<'a, [u8]>>),
    /// `fmi2SetRealInputDerivatives`: value references, orders, values.
    SetRealInputDerivatives(Cow<'a, [VarRef]>, Cow<'a, [i32]>, Cow<'a, [f64]>),
    /// `fmi2GetDirectionalDerivative`: unknowns, knowns, seed.
    DirectionalDerivative(Cow<'a, [VarRef]>, Cow<'a, [VarRef]>, Cow<'a, [f64]>),
    /// `fmi2DoStep(t, h)` (FMI 3.0: with the event iteration when in event
    /// mode); answered by [`Payload::Stepped`].
    DoStep {
        /// Communication point, s.
        t: f64,
        /// Step, s.
        h: f64,
    },
    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    Terminated,
    /// `fmi2GetFMUstate` into this slot (the state stays in the host).
    SaveState(u32),
    /// `fmi2SetFMUstate` from this slot.
    RestoreState(u32),
}

impl Request<'_> {
    /// Whether the master sends this request without waiting for its reply:
    /// the `fmi2Set*` calls, whose replies carry nothing but success. Their
    /// replies are read, in order, before the reply of the next request that
    /// is waited for; a failed one is reported then, under its own call name
    /// and time, and the host makes no further call until that next waited-for
    /// request (so the FMU sees exactly the calls it would see in-process).
    pub fn deferred(&self) -> bool {
        matches!(
            self,
            Request::SetReal(..)
                | Request::SetInteger(..)
                | Request::SetBoolean(..)
                | Request::SetString(..)
                | Request::SetInt64(..)
                | Request::SetUInt64(..)
                | Request::SetBinary(..)
                | Request::SetRealInputDerivatives(..)
        )
    }
}

/// A model-exchange unit's solver and tolerances (`crate::fmi::me::MeSettings`),
/// the solver by its scenario name.
#[derive(Debug, Serialize, Deserialize)]
pub struct MeSpec {
    /// `"bdf"` or `"rk45"`.
    pub method: String,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

/// What a call returned.
#[derive(Debug, Serialize, Deserialize)]
pub enum Payload {
    /// Nothing but success.
    Done,
    /// `fmi2GetReal` values.
    Reals(Vec<f64>),
    /// `fmi2GetInteger` values.
    Integers(Vec<i32>),
    /// `fmi2GetBoolean` values.
    Booleans(Vec<bool>),
    /// `fmi2GetString` values.
    Strings(Vec<String>),
    /// `fmi3GetInt64` / `fmi3GetUInt32` values.
    Int64s(Vec<i64>),
    /// `fmi3GetUInt64` values.
    UInt64s(Vec<u64>),
    /// `fmi3GetBinary` values.
    Binaries(Vec<Vec<u8>>),
    /// A yes/no answer (`Terminated`).
    Flag(bool),
    /// A completed `DoStep`: the time the unit returned early at, if it did
    /// ([`super::Unit::early_return`]).
    Stepped(Option<f64>),
}

/// A call that failed in the host: the status and the unit's messages.
#[derive(Debug, Serialize, Deserialize)]
pub struct Failed {
    /// As [`super::CallError::status`].
    pub status: FailStatus,
    /// As [`super::CallError::messages`].
    pub messages: Vec<String>,
}

/// The answer to one [`Request`].
#[derive(Debug, Serialize, Deserialize)]
pub struct Reply {
    /// The call's result.
    pub result: Result<Payload, Failed>,
    /// What the unit logged during the call (not already in a [`Failed`]).
    pub logs: Vec<LogMessage>,
}

/// Why a frame could not be read.
#[derive(Debug)]
pub enum FrameError {
    /// The peer closed the pipe (before the first byte of a frame, or inside one).
    Closed,
    /// Reading failed, or the bytes are no message of ours.
    Broken(String),
}

impl std::fmt::Display for FrameError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FrameError::Closed => write!(f, "the pipe closed"),
            FrameError::Broken(e) => write!(f, "{e}"),
        }
    }
}

/// Encode `msg` as one frame into `buf` (cleared first).
pub fn encode<T: Serialize>(msg: &T, buf: &mut Vec<u8>) -> Result<(), String> {
    buf.clear();
    buf.extend_from_slice(&[0; 4]);
    let mut out = postcard::to_extend(msg, std::mem::take(buf)).map_err(|e| e.to_string())?;
    let n = out.len() - 4;
    if n > MAX_FRAME {
        return Err(format!("message of {n} bytes exceeds the {MAX_FRAME}-byte frame limit"));
    }
    out[..4].copy_from_slice(&(n as u32).to_le_bytes());
    *buf = out;
    Ok(())
}

/// Write one frame of `msg` (encoded in `buf`).
pub fn write<T: Serialize>(w: &mut impl Write, msg: &T, buf: &mut Vec<u8>) -> Result<(), String> {
    encode(msg, buf)?;
    w.write_all(buf).and_then(|_| w.flush()).map_err(|e| e.to_string())
}

/// The length in a frame header, checked against [`MAX_FRAME`].
pub fn frame_len(header: [u8; 4]) -> Result<usize, FrameError> {
    let n = u32::from_le_bytes(header) as usize;
    if n > MAX_FRAME {
        return Err(FrameError::Broken(format!("frame of {n} bytes exceeds the limit")));
    }
    Ok(n)
}

/// Read one frame's bytes into `buf` from a blocking reader.
pub fn read_frame(r: &mut impl Read, buf: &mut Vec<u8>) -> Result<(), FrameError> {
    let mut header = [0u8; 4];
    read_exact(r, &mut header)?;
    let n = frame_len(header)?;
    buf.clear();
    buf.resize(n, 0);
    read_exact(r, buf)
}

fn read_exact(r: &mut impl Read, buf: &mut [u8]) -> Result<(), FrameError> {
    r.read_exact(buf).map_err(|e| match e.kind() {
        std::io::ErrorKind::UnexpectedEof => FrameError::Closed,
        _ => FrameError::Broken(e.to_string()),
    })
}

/// Decode a frame's bytes.
pub fn decode<'a, T: Deserialize<'a>>(bytes: &'a [u8]) -> Result<T, FrameError> {
    postcard::from_bytes(bytes).map_err(|e| FrameError::Broken(format!("undecodable message: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_and_replies_round_trip_bit_for_bit() {
        let vrs = [VarRef::scalar(1), VarRef { vr: 7, element: Some(2) }, VarRef::scalar(3)];
        let values = [f64::NAN, -0.0, 1.0 / 3.0];
        let mut buf = Vec::new();
        encode(&Request::SetReal(Cow::Borrowed(&vrs), Cow::Borrowed(&values)), &mut buf).unwrap();
        let n = frame_len(buf[..4].try_into().unwrap()).unwrap();
        assert_eq!(n, buf.len() - 4);
        match decode::<Request>(&buf[4..]).unwrap() {
            Request::SetReal(v, x) => {
                assert_eq!(&*v, &vrs);
                for (a, b) in x.iter().zip(&values) {
                    assert_eq!(a.to_bits(), b.to_bits());
                }
            }
            other => panic!("{other:?}"),
        }
        let reply = Reply { result: Err(Failed { status: FailStatus::Discard, messages: vec!["m".into()] }), logs: vec![] };
        encode(&reply, &mut buf).unwrap();
        let back: Reply = decode(&buf[4..]).unwrap();
        assert!(matches!(back.result, Err(Failed { status: FailStatus::Discard, .. })));
    }

    #[test]
    fn a_cut_or_oversized_frame_is_an_error_not_a_panic() {
        let mut buf = Vec::new();
        encode(&Request::DoStep { t: 0.5, h: 0.1 }, &mut buf).unwrap();
        let mut cut = &buf[..buf.len() - 1];
        assert!(matches!(read_frame(&mut cut, &mut Vec::new()), Err(FrameError::Closed)));
        let mut huge: &[u8] = &[0xff, 0xff, 0xff, 0xff];
        assert!(matches!(read_frame(&mut huge, &mut Vec::new()), Err(FrameError::Broken(_))));
        assert!(decode::<Reply>(&[0xff, 0xff, 0xff]).is_err());
    }
}
