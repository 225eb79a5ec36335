//! # cosim: the co-simulation master
//!
//! Layers, each with one job:
//! - [`fmi`]: FMI 2.0 co-simulation import (archive, model description, library, safe instance);
//! - [`scenario`]: the scenario TOML as data, and its validation against the FMUs into the plan of the run ([`system`]);
//! - [`algorithm`]: carrying out the plan: initialization, macro steps (Jacobi / Gauss-Seidel, extrapolation,
//!   error estimate, step controller, rollback) and the execution loop; [`coupling`]: the interface-Jacobian method;
//! - [`settling`]: when a cyclic run has reached its periodic steady state (adaptive settling);
//! - [`observer`]: read-only views of the run: CSV results, summary, progress;
//! - [`sweep`]: design studies, one `cosim run` per point;
//! - [`ssp`]: SSP 1.0 archives written from and read into scenarios;
//! - [`me`]: the integrator and state-event location of model-exchange units (pure; `fmi::me` is its FMI side);
//! - [`interrupt`]: a request to end the run at the next communication point, a handle the caller owns;
//! - `cli` (feature `cli`): the command line, run by the `cosim` binary and the Python package's `cosim` command.
//!
//! Architecture invariant: the algorithm never writes files; observers never steer it.
#![deny(unsafe_code)]
#![deny(missing_docs)]
pub mod algorithm;
#[cfg(feature = "cli")]
pub mod cli;
pub mod coupling;
// The FFI boundary: the only module of the master with `unsafe` (each block with a `// SAFETY:` comment).
#[allow(unsafe_code)]
pub mod fmi;
pub mod interrupt;
pub mod me;
pub mod observer;
pub mod run;
pub mod scenario;
pub mod settling;
pub mod ssp;
pub mod sweep;
pub mod system;
