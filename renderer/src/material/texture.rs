//! Image textures for textured Phong materials: linear RGB texels looked up bilinearly at a
//! surface's `(u, v)` (a patch's own parameters, a mesh's `vt` coordinates), repeating.

use std::sync::Arc;

use glam::{DVec2, DVec3, Vec3};

/// An RGB image over `(u, v)` in `[0, 1]^2`, `v` up (row 0 is `v = 1`, as OBJ `vt` expects),
/// repeated `scale` times in each direction.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "crate::codec::TextureData")]
pub struct Texture {
    /// The file it was read from, for messages.
    pub file: String,
    pub width: u32,
    pub height: u32,
    /// Linear RGB reflectance factors, row by row from the top.
    pub texels: Arc<Vec<Vec3>>,
    /// Repeats across `(u, v)` in `[0, 1]`.
    pub scale: DVec2,
}

/// The sRGB transfer function inverted (IEC 61966-2-1): 8-bit image values to linear.
#[inline]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

impl Texture {
    /// A texture from texels; `None` if the size does not match or a value is not finite.
    pub fn new(file: String, width: u32, height: u32, texels: Vec<Vec3>, scale: DVec2) -> Option<Self> {
        (width > 0
            && height > 0
            && texels.len() == width as usize * height as usize
            && texels.iter().all(|t| t.is_finite())
            && scale.is_finite())
        .then(|| Self { file, width, height, texels: Arc::new(texels), scale })
    }

    /// The texture's value at `uv`, bilinear between texel centres, wrapping in both
    /// directions.
    pub fn sample(&self, uv: DVec2) -> DVec3 {
        let (w, h) = (self.width as f64, self.height as f64);
        let u = (uv.x * self.scale.x).rem_euclid(1.0);
        let v = (uv.y * self.scale.y).rem_euclid(1.0);
        let (x, y) = (u * w - 0.5, (1.0 - v) * h - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let texel = |xi: f64, yi: f64| {
            let (xi, yi) = (xi.rem_euclid(w) as usize, yi.rem_euclid(h) as usize);
            self.texels[(yi * self.width as usize + xi).min(self.texels.len() - 1)]
        };
        let top = texel(x0, y0).lerp(texel(x0 + 1.0, y0), fx);
        let bottom = texel(x0, y0 + 1.0).lerp(texel(x0 + 1.0, y0 + 1.0), fx);
        top.lerp(bottom, fy).as_dvec3()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> Texture {
        // 2 x 2: black, white on top; white, black below.
        let t = vec![Vec3::ZERO, Vec3::ONE, Vec3::ONE, Vec3::ZERO];
        Texture::new("checker".into(), 2, 2, t, DVec2::ONE).expect("texture")
    }

    #[test]
    fn texel_centres_give_their_texel_and_v_runs_up() {
        let t = checker();
        assert_eq!(t.sample(DVec2::new(0.25, 0.75)), DVec3::ZERO); // top left
        assert_eq!(t.sample(DVec2::new(0.75, 0.75)), DVec3::ONE);
        assert_eq!(t.sample(DVec2::new(0.25, 0.25)), DVec3::ONE); // bottom left
        // Half-way between two texels: their mean; across the wrap too.
        assert!((t.sample(DVec2::new(0.5, 0.75)) - DVec3::splat(0.5)).length() < 1e-6);
        assert!((t.sample(DVec2::new(0.0, 0.75)) - DVec3::splat(0.5)).length() < 1e-6);
        // Scale repeats: (u, v) and (u + 1/2, v) agree at scale 2.
        let t2 = Texture { scale: DVec2::splat(2.0), ..checker() };
        assert_eq!(t2.sample(DVec2::new(0.125, 0.375)), t2.sample(DVec2::new(0.625, 0.375)));
    }

    #[test]
    fn srgb_decoding_is_the_standard_curve() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(0.5) - 0.214).abs() < 1e-3);
        assert!(Texture::new("x".into(), 2, 1, vec![Vec3::NAN, Vec3::ONE], DVec2::ONE).is_none());
    }
}
