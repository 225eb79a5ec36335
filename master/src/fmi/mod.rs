//! FMI 2.0 and 3.0 import: raw types ([`ffi`], from `fmi-sys`), model
//! description ([`md`], the master's view of what `fmi-schema` reads; no
//! `unsafe`), opening FMUs and loading their libraries ([`import`]), the one
//! unit interface ([`unit`]) and its backends (FMI 2.0 co-simulation
//! `local2`, FMI 3.0 co-simulation `local3`, model exchange [`me`]: the
//! adapter, generic over the model-exchange calls `me_model`, implemented for
//! FMI 2.0 by `me2` and for FMI 3.0 by `me3`),
//! and the safe instance wrapper the algorithm holds ([`instance`]), in this
//! process or, for an isolated unit, in a `cosim-host` child process
//! ([`remote`] the master's side, [`host`] the child's, [`protocol`] the
//! messages between them; none of the three has `unsafe`).
pub mod alias;
pub mod ffi;
pub mod host;
pub mod import;
pub mod instance;
mod local2;
mod local3;
pub mod me;
mod me2;
mod me3;
mod me_model;
pub mod md;
pub mod protocol;
pub mod remote;
pub mod unit;

pub use import::{Fmu, ImportError};
pub use instance::{CallError, FailStatus, HostExit, Instance};
pub use md::{ModelDescription, VarRef, VarType, Variable};
pub use unit::{Site, Unit};
