//! # fmu-export: write a co-simulation unit once, get real FMI 2.0 and FMI 3.0 co-simulation FMUs
//!
//! A unit is a library crate (an rlib any crate may link) that
//!
//! 1. declares its variables once with [`declare_variables!`] and returns them
//!    in its [`ModelSpec`] from [`Unit::spec`];
//! 2. implements [`Unit`] (build from parameters, compute outputs, step);
//!
//! and its FMU crate (`units/<unit>/fmu`, a `cdylib` named `<unit>_fmu`)
//! invokes [`export_fmu!`]`(unit::MyUnit)`, and nothing else.
//!
//! From the one declaration come the whole FMI 2.0 and FMI 3.0 co-simulation
//! C ABIs of the shared library ([`abi`], [`abi::fmi3`]) and its two
//! `modelDescription.xml`s ([`xml`]). The `fmu-export` binary ([`pack`])
//! builds unit crates and zips them into `.fmu` files of either version
//! (`--fmi 2`, the default, or `--fmi 3`).
//!
//! Layers, each with one job:
//! - [`spec`]: the declaration (plain data);
//! - [`unit`](mod@unit): the trait, store, context and errors a unit sees (no FFI);
//! - [`xml`]: `modelDescription.xml` from a spec: the spec mapped onto the
//!   `fmi-schema` types and written by its writer (no FFI, no XML syntax);
//! - [`abi`]: the state machine and the checks on every C call, FMI 2.0 and
//!   (in [`abi::fmi3`]) FMI 3.0, on the C types of `fmi-sys` (shared with the
//!   master); with [`pack`] (which loads
//!   a built library) the only module with `unsafe`, each block with a
//!   `// SAFETY:` comment;
//! - [`export_fmu!`]: the `extern "C"` shims, one line each into [`abi`];
//! - [`pack`]: building and zipping FMUs (used by the `fmu-export` binary).
//!
//! Architecture invariant: [`export_fmu!`] is invoked only in FMU crates
//! (one per unit, never a dependency of anything), so the `fmi2*` and `fmi3*` symbols
//! exist only in FMU libraries and any binary may link any unit libraries.

#![deny(unsafe_code)]
#![deny(missing_docs)]
// The FFI boundaries: the C ABI of the export side, and the packer reading a built library's description.
#[allow(unsafe_code)]
pub mod abi;
#[allow(unsafe_code)]
#[cfg(feature = "pack")]
pub mod pack;
pub mod spec;
pub mod testing;
pub mod unit;
pub mod xml;

pub use spec::{boolean, integer, real, string, Capabilities, Causality, DefaultExperiment, ModelSpec, Start, VarSpec, VarType, Variability, Vr};
pub use unit::{finite_difference_directional_derivative, seed_on_inputs, Ctx, LogLevel, StepOutcome, Store, Unit, UnitError};
