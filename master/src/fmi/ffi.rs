//! The FMI 2.0 C types and function-pointer signatures, from `fmi-sys` (the
//! one declaration, shared with the export side), and the C helpers of
//! `csrc/logger.c`. Nothing here is called; [`super::instance`] binds and
//! calls them.
//!
//! Architecture invariant: plain declarations only, no logic.

pub use fmi_sys::fmi2::*;
use std::os::raw::c_void;

extern "C" {
    /// Defined in `csrc/logger.c`: formats with `vsnprintf`, then calls [`super::instance::cosim_log_message`].
    pub fn cosim_fmi2_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
    /// `calloc` for the FMU (`fmi2CallbackFunctions::allocateMemory`): `nobj` zeroed objects of `size` bytes.
    pub fn cosim_fmi2_calloc(nobj: usize, size: usize) -> *mut c_void;
    /// `free` for the FMU (`fmi2CallbackFunctions::freeMemory`) of memory from `cosim_fmi2_calloc`.
    pub fn cosim_fmi2_free(obj: *mut c_void);
}
