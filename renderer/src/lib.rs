//! The Freeform renderer: direct ray tracing of bicubic Bézier patches and triangle meshes,
//! with no tessellation of the patches.
//!
//! - [`scene::Scene`] is what is traced: patches, triangles, materials, lights, camera.
//! - [`trace_scene::TraceScene`] is its prepared, immutable form: patches split into
//!   [`geometry::subpatch::SubPatch`]es, one BVH ([`accel::bvh::Bvh`]) over sub-patches and
//!   triangles, and the queries `intersect`, `occluded` and `intersect_all`.
//! - [`intersect`] holds the ray/patch solver: Newton on two ray planes with a subdivision
//!   fallback for silhouettes, grazing rays and degenerate patches.
//! - [`trim`]: trimmed surfaces (loops of 2D Bézier segments) and their exact, grid-accelerated
//!   classification.
//! - [`memory`]: the memory limit that loads and builds are checked against before they
//!   allocate.
//! - [`stats`]: per-stage counts of the ray queries (`freeform trace --stats`).
//! - [`analysis`]: surface-quality shading (zebra, curvature, isoparms, draft) from the exact
//!   second derivatives ([`geometry::jet`]); [`continuity`]: G0/G1/G2 across patch edges.
//! - [`render::render`] traces an image in parallel tiles into a [`film::Film`].
//! - [`integrator`]: the direct-lighting default ([`shade`]) and progressive path tracing
//!   ([`integrator::path`]) with next-event estimation and multiple importance sampling.
//! - [`session::RenderSession`] renders progressively on a thread pool and on worker
//!   processes speaking [`session::protocol`], with the same bits as in-process.

pub mod accel;
pub mod analysis;
pub mod camera;
pub mod codec;
pub mod continuity;
pub mod environment;
pub mod film;
pub mod geometry;
pub mod integrator;
pub mod interleave;
pub mod intersect;
pub mod material;
pub mod math;
pub mod memory;
pub mod pixel_aux;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod session;
pub mod shade;
pub mod stats;
pub mod tonemap;
pub mod trace_scene;
pub mod trim;

pub use glam;
