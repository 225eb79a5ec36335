//! The `test_osc_mass1` FMU: the FMI 2.0 and FMI 3.0 C symbols over [`test_osc_mass1::Mass1`]. The only crate
//! that exports them, so any crate may link the `test_osc_mass1` library.

fmu_export::export_fmu!(test_osc_mass1::Mass1);
