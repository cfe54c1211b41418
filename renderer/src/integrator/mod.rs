//! The integrators a frame is traced with ([`Integrator`]): the paper's direct lighting
//! ([`crate::shade`]: lights, environment light samples, specular continuations), the
//! interactive default, and progressive unidirectional path tracing ([`path`]) with
//! next-event estimation and multiple importance sampling, which adds the light that bounces
//! between surfaces (the paper's own limitation, section 7) and converges to the reference.
//!
//! - [`path::radiance`]: one path's estimate of the radiance along a camera ray.
//! - [`sampler::PathSampler`]: the path's random numbers, from (pixel, sample, dimension).
//! - [`pixel_sum`] and [`trace_tile`]: the path mode's counterparts of
//!   [`crate::render::pixel_sum`] and [`crate::render::trace_tile`], on the same camera rays.

pub mod path;
pub mod sampler;

use glam::{DVec3, Vec3};

use crate::render::{FrameSetup, TileRect, sample_ray, tile_sums};
use crate::scene::Scene;
use crate::trace_scene::TraceScene;
use sampler::PathSampler;

/// How a frame's passes are traced. The preview while the view moves is always direct.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Integrator {
    /// Direct lighting with specular continuations (paper section 3-4).
    #[default]
    Direct,
    /// Path tracing: global illumination, converging to the reference.
    Path,
}

impl Integrator {
    pub const ALL: [Integrator; 2] = [Integrator::Direct, Integrator::Path];

    /// The name the command line and settings files use.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Direct => "direct",
            Integrator::Path => "path",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|i| i.name() == s)
    }

    /// Its wire code ([`crate::session::protocol`]).
    pub fn code(self) -> u8 {
        self as u8
    }

    pub fn from_code(c: u8) -> Option<Self> {
        Self::ALL.get(c as usize).copied()
    }
}

/// The sum of the path-traced radiance of samples `start..start + count` of pixel `(x, y)`,
/// added in sample order.
#[inline]
pub fn pixel_sum(ts: &TraceScene, scene: &Scene, f: &FrameSetup, x: u32, y: u32, start: u32, count: u32) -> DVec3 {
    let mut c = DVec3::ZERO;
    for i in start..start + count {
        let mut s = PathSampler::new(x, y, i);
        c += path::radiance(ts, scene, &f.lights, &sample_ray(f, x, y, i), &mut s);
    }
    c
}

/// Path-traced sums of samples `start..start + count` over a tile's pixels, row by row.
pub fn trace_tile(ts: &TraceScene, scene: &Scene, f: &FrameSetup, r: TileRect, start: u32, count: u32) -> Vec<Vec3> {
    tile_sums(r, |x, y| pixel_sum(ts, scene, f, x, y, start, count))
}
