//! A pixel's data besides its colour: depth, normal, material and patch of the surface its
//! centre sees, traced once per frame and sent with the tiles, for the interleaved
//! sampling's discontinuity buffer.

use glam::{DVec3, Vec3};

use crate::trace_scene::{Hit, HitKind, Surface};

/// What a filter that smooths across pixels (a discontinuity buffer) needs to know about the
/// surface seen through a pixel's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelAux {
    /// Distance along the primary ray; infinite for the background.
    pub depth: f32,
    /// Unit shading normal facing the camera; zero for the background.
    pub normal: Vec3,
    /// Material index; `u32::MAX` for the background.
    pub material: u32,
    /// Patch index, or `u32::MAX` for a triangle or the background.
    pub patch: u32,
}

impl PixelAux {
    pub const BACKGROUND: PixelAux =
        PixelAux { depth: f32::INFINITY, normal: Vec3::ZERO, material: u32::MAX, patch: u32::MAX };

    /// The data of hit `hit` on surface `s` of a ray along `dir`, of material `material`
    /// (the scene's for the surface's slot).
    pub fn at(hit: &Hit, s: &Surface, dir: DVec3, material: u32) -> Self {
        let n = if s.normal.dot(dir) > 0.0 { -s.normal } else { s.normal };
        let patch = match hit.kind {
            HitKind::Patch { patch, .. } => patch,
            HitKind::Triangle { .. } => u32::MAX,
        };
        PixelAux { depth: hit.t as f32, normal: n.as_vec3(), material, patch }
    }
}
