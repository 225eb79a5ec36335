//! # fmi-sys: the FMI C types, declared once
//!
//! The raw C types, constants and function-pointer typedefs of the FMI
//! standard, shared by the importer (`cosim`, which loads and calls FMUs) and
//! the exporter (`fmu-export`, which implements the functions): FMI 2.0
//! ([`fmi2`]) and FMI 3.0 ([`fmi3`], the common and co-simulation functions).
//!
//! Architecture invariant: declarations only. No logic, no `unsafe` code (the
//! `unsafe extern "C" fn` types are only named here; the calls, and their
//! `// SAFETY:` comments, live at the FFI call sites in the importer and the
//! exporter), no dependencies.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod fmi2;
pub mod fmi3;
