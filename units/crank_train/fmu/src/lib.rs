//! The `crank_train` FMU: the FMI 2.0 and FMI 3.0 C symbols over [`crank_train::CrankTrainUnit`]. The only crate
//! that exports them, so any crate may link the `crank_train` library.

fmu_export::export_fmu!(crank_train::CrankTrainUnit);
