//! Image textures for Phong materials: PNG or JPEG (any format `image` reads) decoded from
//! sRGB to linear reflectance factors; float images (HDR, EXR) are taken as linear.

use std::path::Path;

use glam::{DVec2, Vec3};
use image::DynamicImage;
use renderer::material::texture::{Texture, srgb_to_linear};

/// The texture in `path`, repeated `scale` times over `(u, v)` in `[0, 1]`; the error says
/// which file and why.
pub fn load_texture(path: &Path, scale: DVec2) -> Result<Texture, String> {
    crate::error::check_regular(path).map_err(|e| format!("cannot read texture `{}`: {e}", path.display()))?;
    let img = image::open(path).map_err(|e| format!("cannot read texture `{}`: {e}", path.display()))?;
    let linear = matches!(img, DynamicImage::ImageRgb32F(_) | DynamicImage::ImageRgba32F(_));
    let rgb = img.to_rgb32f();
    let decode = |c: f32| if linear { c } else { srgb_to_linear(c.clamp(0.0, 1.0)) };
    let texels = rgb.pixels().map(|p| Vec3::new(decode(p[0]), decode(p[1]), decode(p[2]))).collect();
    Texture::new(path.display().to_string(), rgb.width(), rgb.height(), texels, scale)
        .ok_or_else(|| format!("texture `{}` is empty or has NaN or infinite values", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_png_decodes_to_linear_and_a_missing_file_is_named() {
        let dir = std::env::temp_dir().join(format!("freeform-texture-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let p = dir.join("two.png");
        let img =
            image::RgbImage::from_fn(2, 1, |x, _| if x == 0 { image::Rgb([255, 0, 0]) } else { image::Rgb([128; 3]) });
        img.save(&p).expect("save png");
        let t = load_texture(&p, DVec2::ONE).expect("loads");
        assert_eq!((t.width, t.height), (2, 1));
        assert_eq!(t.texels[0], Vec3::new(1.0, 0.0, 0.0));
        assert!((t.texels[1].x - 0.2158).abs() < 1e-3, "sRGB 128 is linear 0.216: {}", t.texels[1].x);
        let e = load_texture(&dir.join("nope.png"), DVec2::ONE).expect_err("missing");
        assert!(e.contains("nope.png"), "{e}");
        std::fs::write(dir.join("bad.png"), b"not a png").expect("write");
        let e = load_texture(&dir.join("bad.png"), DVec2::ONE).expect_err("garbage");
        assert!(e.contains("bad.png"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
