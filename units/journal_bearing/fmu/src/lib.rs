//! The `journal_bearing` FMU: the FMI 2.0 and FMI 3.0 C symbols over [`journal_bearing::JournalBearingUnit`]. The only crate
//! that exports them, so any crate may link the `journal_bearing` library.

fmu_export::export_fmu!(journal_bearing::JournalBearingUnit);
