//! The `test_faulty` FMU: the FMI 2.0 and FMI 3.0 C symbols over [`test_faulty::Faulty`]. The only crate
//! that exports them, so any crate may link the `test_faulty` library.

fmu_export::export_fmu!(test_faulty::Faulty);
