pub mod bezier_patch;
pub mod subpatch;
pub mod tessellate;
pub mod triangle;
