//! Inspector panels of the Freeform workbench. The panels themselves arrive with the
//! workbench issue; for now this crate holds the inspection data they will show.
