//! The `combustion` FMU: the FMI 2.0 and FMI 3.0 C symbols over [`combustion::CombustionUnit`]. The only crate
//! that exports them, so any crate may link the `combustion` library.

fmu_export::export_fmu!(combustion::CombustionUnit);
