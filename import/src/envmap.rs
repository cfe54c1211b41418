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
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let regular = || crate::error::check_regular(path);
    let (w, h, texels) = match ext.as_deref() {
        Some("hdr") => regular().and_then(|()| read_hdr(path))?,
        Some("exr") => regular().and_then(|()| read_exr(path))?,
        _ => {
            return Err(ImportError::in_file(
                path,
                "an environment map must be a Radiance .hdr or an OpenEXR .exr file",
            ));
        }
    };
    if let Some(i) = texels.iter().position(|t| !t.is_finite()) {
        let (x, y) = (i % w as usize, i / w as usize);
        return Err(ImportError::in_file(path, format!("texel ({x}, {y}) is NaN or infinite")));
    }
    let mut warnings = Vec::new();
    if w != 2 * h {
        warnings
            .push(format!("{}: {w}x{h} is not a 2:1 lat-long map; it is stretched over the sphere", path.display()));
    }
    let map = EnvMap::new(w, h, texels).ok_or_else(|| ImportError::in_file(path, "the map is empty"))?;
    Ok((map, warnings))
}

fn read_hdr(path: &Path) -> Result<(u32, u32, Vec<Vec3>), ImportError> {
    let reader = image::ImageReader::open(path).map_err(|e| ImportError::io(path, e))?;
    let img = reader
        .decode()
        .map_err(|e| ImportError::in_file(path, format!("cannot decode the Radiance HDR image: {e}")))?;
    let rgb = img.into_rgb32f();
    let (w, h) = rgb.dimensions();
    Ok((w, h, rgb.pixels().map(|p| Vec3::new(p[0], p[1], p[2])).collect()))
}

fn read_exr(path: &Path) -> Result<(u32, u32, Vec<Vec3>), ImportError> {
    use exr::prelude::*;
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
