//! The film: linear RGB accumulated per pixel, and its display transform.

use glam::{DVec3, Vec3};

#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// Linear RGB per pixel, row by row from the top.
    pub pixels: Vec<Vec3>,
}

/// Radiance (computed in f64) as the film keeps it, in f32: what overflows f32 (a scene at the
/// top of its allowed ranges) is the largest f32, NaN and negative values are 0, so no pixel
/// is ever non-finite.
#[inline]
pub fn to_film(c: DVec3) -> Vec3 {
    let f = |x: f64| if x > 0.0 { x.min(f32::MAX as f64) as f32 } else { 0.0 };
    Vec3::new(f(c.x), f(c.y), f(c.z))
}

/// The sRGB transfer function (IEC 61966-2-1).
pub fn linear_to_srgb(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.003_130_8 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 }
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        Self { width, height, pixels: vec![Vec3::ZERO; width as usize * height as usize] }
    }

    /// 8-bit sRGB, row by row (RGB interleaved).
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.pixels.iter().flat_map(|p| [p.x, p.y, p.z].map(|c| (linear_to_srgb(c) * 255.0 + 0.5) as u8)).collect()
    }
}
