//! The `piston_skirt` FMU: the FMI 2.0 and FMI 3.0 C symbols over [`piston_skirt::PistonSkirtUnit`]. The only crate
//! that exports them, so any crate may link the `piston_skirt` library.

fmu_export::export_fmu!(piston_skirt::PistonSkirtUnit);
