//! Environment maps: Radiance `.hdr` (RGBE, through `image`) and OpenEXR `.exr` (through the
//! `exr` crate, whose decoders include PIZ, ZIP and DWAA/DWAB) lat-long images, as
//! [`EnvMap`]s of linear radiance.

use std::path::Path;

use glam::Vec3;
use renderer::environment::EnvMap;

use crate::ImportError;

/// Loads a lat-long map, by extension; a map that is not 2:1 is accepted with a warning
/// string in the result, since some maps are cropped.
pub fn load_envmap(path: &Path) -> Result<(EnvMap, Vec<String>), ImportError> {
    let regular = || crate::error::check_regular(path);
    let (w, h, texels) = match crate::FileKind::of(path) {
        crate::FileKind::Radiance => regular().and_then(|()| read_hdr(path))?,
        crate::FileKind::OpenExr => regular().and_then(|()| read_exr(path))?,
        _ => {
            return Err(ImportError::in_file(
                path,
                "an environment map must be a Radiance .hdr or an OpenEXR .exr file",
            ));
        }
    };
    let mut texels = texels;
    if let Some(i) = texels.iter().position(|t| !t.is_finite()) {
        let (x, y) = (i % w as usize, i / w as usize);
        return Err(ImportError::in_file(path, format!("texel ({x}, {y}) is NaN or infinite")));
    }
    let mut warnings = Vec::new();
    // Radiance is not negative, and sums of texels must stay finite in f32.
    let (mut negative, mut huge) = (0usize, 0usize);
    for t in texels.iter_mut() {
        if t.min_element() < 0.0 {
            negative += 1;
            *t = t.max(Vec3::ZERO);
        }
        if t.max_element() > MAX_TEXEL {
            huge += 1;
            *t = t.min(Vec3::splat(MAX_TEXEL));
        }
    }
    if negative > 0 {
        warnings.push(format!("{}: {negative} texels with negative values set to 0", path.display()));
    }
    if huge > 0 {
        warnings.push(format!("{}: {huge} texels above {MAX_TEXEL:e} clamped to it", path.display()));
    }
    if w != 2 * h {
        warnings
            .push(format!("{}: {w}x{h} is not a 2:1 lat-long map; it is stretched over the sphere", path.display()));
    }
    let map = EnvMap::new(w, h, texels).ok_or_else(|| ImportError::in_file(path, "the map is empty"))?;
    Ok((map, warnings))
}

fn read_hdr(path: &Path) -> Result<(u32, u32, Vec<Vec3>), ImportError> {
    let reader = image::ImageReader::open(path).map_err(|e| ImportError::io(path, e))?;
    let reader = reader.with_guessed_format().map_err(|e| ImportError::io(path, e))?;
    if let Ok((w, h)) = reader.into_dimensions() {
        check_size(path, w as u64, h as u64)?;
    }
    let reader = image::ImageReader::open(path).map_err(|e| ImportError::io(path, e))?;
    let img = reader
        .decode()
        .map_err(|e| ImportError::in_file(path, format!("cannot decode the Radiance HDR image: {e}")))?;
    let rgb = img.into_rgb32f();
    let (w, h) = rgb.dimensions();
    Ok((w, h, rgb.pixels().map(|p| Vec3::new(p[0], p[1], p[2])).collect()))
}

/// The largest map read (a 16k x 8k lat-long map has 2^27 texels, 1.6 GB as f32 RGB).
pub const MAX_TEXELS: u64 = 1 << 27;

/// Texel values are clamped to this: brighter than the sun seen from Mercury, and sums of
/// millions of them stay finite in f32.
const MAX_TEXEL: f32 = 1e18;

fn check_size(path: &Path, w: u64, h: u64) -> Result<(), ImportError> {
    if w * h > MAX_TEXELS {
        let msg = format!("declares {w}x{h} texels, more than the {MAX_TEXELS} a map may have");
        return Err(ImportError::in_file(path, msg));
    }
    Ok(())
}

fn read_exr(path: &Path) -> Result<(u32, u32, Vec<Vec3>), ImportError> {
    use exr::prelude::*;
    // The declared size before anything is allocated for it.
    let meta = exr::meta::MetaData::read_from_file(path, false)
        .map_err(|e| ImportError::in_file(path, format!("cannot decode the OpenEXR header: {e}")))?;
    for header in &meta.headers {
        let size = header.layer_size;
        check_size(path, size.width() as u64, size.height() as u64)?;
    }
    let image = read_first_rgba_layer_from_file(
        path,
        |size: Vec2<usize>, _: &RgbaChannels| (size.width(), vec![Vec3::ZERO; size.width() * size.height()]),
        |px: &mut (usize, Vec<Vec3>), pos: Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
            px.1[pos.y() * px.0 + pos.x()] = Vec3::new(r, g, b);
        },
    )
    .map_err(|e| {
        let what = match &e {
            exr::error::Error::NotSupported(m) => {
                format!("uses an OpenEXR feature the exr crate does not support ({m})")
            }
            other => format!("cannot decode the OpenEXR image: {other}"),
        };
        ImportError::in_file(path, what)
    })?;
    let size = image.layer_data.size;
    let (_, texels) = image.layer_data.channel_data.pixels;
    Ok((size.width() as u32, size.height() as u32, texels))
}

#[cfg(test)]
mod tests {
    use super::*;
    use renderer::environment::luminance;

    fn data(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/envmaps").join(name)
    }

    /// Elevation (degrees above the horizon) of the brightest texel.
    fn peak_elevation(m: &EnvMap) -> (f32, f64) {
        let (i, t) =
            m.texels.iter().enumerate().max_by(|a, b| luminance(*a.1).total_cmp(&luminance(*b.1))).expect("texels");
        let y = i / m.width as usize;
        (luminance(*t), 90.0 - (y as f64 + 0.5) / m.height as f64 * 180.0)
    }

    #[test]
    fn radiance_hdr_loads_with_its_known_peak() {
        let (m, warnings) = load_envmap(&data("studio_small_03_1k.hdr")).expect("hdr");
        assert!(warnings.is_empty());
        assert_eq!((m.width, m.height), (1024, 512));
        let (peak, elevation) = peak_elevation(&m);
        // The data notes give 3,352 at 43.1 degrees.
        assert!((peak - 3352.0).abs() < 2.0, "peak {peak}");
        assert!((elevation - 43.1).abs() < 0.3, "elevation {elevation}");
    }

    #[test]
    fn dwab_exr_loads_with_its_known_peak() {
        let (m, _) = load_envmap(&data("studio.exr")).expect("exr");
        assert_eq!((m.width, m.height), (1024, 512));
        let (peak, elevation) = peak_elevation(&m);
        // The data notes give 111 at 7.6 degrees (DWAB is lossy: a small tolerance).
        assert!((peak - 111.0).abs() < 2.0, "peak {peak}");
        assert!((elevation - 7.6).abs() < 0.3, "elevation {elevation}");
    }

    #[test]
    fn bad_maps_name_the_file() {
        let dir = std::env::temp_dir().join(format!("freeform-envmap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let bad = dir.join("truncated.hdr");
        let bytes = std::fs::read(data("studio_small_03_1k.hdr")).expect("read");
        std::fs::write(&bad, &bytes[..bytes.len() / 3]).expect("write");
        let e = load_envmap(&bad).expect_err("truncated").to_string();
        assert!(e.contains("truncated.hdr"), "{e}");
        let bad = dir.join("garbage.exr");
        std::fs::write(&bad, b"not an exr at all").expect("write");
        let e = load_envmap(&bad).expect_err("garbage").to_string();
        assert!(e.contains("garbage.exr"), "{e}");
        let e = load_envmap(&dir.join("missing.hdr")).expect_err("missing").to_string();
        assert!(e.contains("missing.hdr"), "{e}");
        let e = load_envmap(&dir.join("map.png")).expect_err("png").to_string();
        assert!(e.contains(".hdr or an OpenEXR"), "{e}");
    }
}

#[cfg(test)]
mod texel_tests {
    use super::*;

    #[test]
    fn negative_and_huge_texels_are_clamped_with_a_warning() {
        let dir = std::env::temp_dir().join(format!("freeform-envmap-texels-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let f = dir.join("odd.exr");
        exr::prelude::write_rgb_file(&f, 8, 4, |x, y| match (x, y) {
            (0, 0) => (-1.0f32, 0.5, 0.5),
            (1, 0) => (3e38, 1.0, 1.0),
            _ => (1.0, 1.0, 1.0),
        })
        .expect("write the map");
        let (m, warnings) = load_envmap(&f).expect("loads");
        assert!(m.texels.iter().all(|t| t.min_element() >= 0.0 && t.max_element() <= MAX_TEXEL), "clamped");
        assert_eq!(m.texels[0], Vec3::new(0.0, 0.5, 0.5));
        let text = warnings.join("\n");
        assert!(
            text.contains("1 texels with negative values set to 0") && text.contains("1 texels above 1e18"),
            "{text}"
        );
        assert!(check_size(&f, 2_000_000, 1_000_000).is_err_and(|e| e.to_string().contains("2000000x1000000")));
    }

    #[test]
    fn an_rgbe_exponent_of_255_is_clamped_like_any_huge_texel() {
        // Radiance RGBE, flat (uncompressed) scanlines: one texel with exponent 255 (~1.7e38).
        let dir = std::env::temp_dir().join(format!("freeform-envmap-rgbe-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let f = dir.join("hot.hdr");
        let mut bytes = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 4\n".to_vec();
        for k in 0..8 {
            bytes.extend_from_slice(if k == 5 { &[255, 255, 255, 255] } else { &[128, 128, 128, 129] });
        }
        std::fs::write(&f, bytes).expect("write the map");
        let (m, warnings) = load_envmap(&f).expect("loads");
        assert!(m.texels.iter().all(|t| t.is_finite() && t.max_element() <= MAX_TEXEL), "clamped");
        assert!(warnings.join("\n").contains("1 texels above 1e18"), "{warnings:?}");
    }
}
