pub mod bezier_patch;
pub mod patch;
pub mod rational_patch;
pub mod small_net;
pub mod subpatch;
pub mod tessellate;
pub mod triangle;
