//! Bidirectional texture functions (paper section 5).
pub mod compress;
pub mod compressed;
pub mod directions;
pub mod interpolate;
pub mod measure;
pub mod microgeometry;
