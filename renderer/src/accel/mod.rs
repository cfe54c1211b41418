pub mod bvh;
pub mod wide;
