//! The `test_types` FMU: the FMI 2.0 and FMI 3.0 C symbols over [`test_types::Types`]. The only crate
//! that exports them, so any crate may link the `test_types` library.

fmu_export::export_fmu!(test_types::Types);
