//! The `crank_train_inline` FMU: the FMI 2.0 and FMI 3.0 C symbols over
//! [`crank_train_inline::InlineCrankTrainUnit`]. The only crate that exports them, so any
//! crate may link the `crank_train_inline` library.

fmu_export::export_fmu!(crank_train_inline::InlineCrankTrainUnit);
