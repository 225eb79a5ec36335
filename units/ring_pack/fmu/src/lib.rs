//! The `ring_pack` FMU: the FMI 2.0 and FMI 3.0 C symbols over [`ring_pack::RingPackUnit`]. The only crate
//! that exports them, so any crate may link the `ring_pack` library.

fmu_export::export_fmu!(ring_pack::RingPackUnit);
