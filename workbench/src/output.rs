//! Image output: PNG as tone-mapped 8-bit sRGB, OpenEXR as linear 32-bit float RGB.

use std::path::Path;

use anyhow::{Context, bail};
use renderer::film::Film;
use renderer::tonemap::ToneMap;

pub fn write_image(film: &Film, path: &Path, tone: &ToneMap) -> anyhow::Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => write_png(film, path, tone),
        Some("exr") => write_exr(film, path),
        _ => bail!("{}: the output must end in .png or .exr", path.display()),
    }
}

pub fn write_png(film: &Film, path: &Path, tone: &ToneMap) -> anyhow::Result<()> {
    image::save_buffer(path, &tone.to_srgb8(&film.pixels), film.width, film.height, image::ExtendedColorType::Rgb8)
        .with_context(|| format!("cannot write {}", path.display()))
}

pub fn write_exr(film: &Film, path: &Path) -> anyhow::Result<()> {
    let w = film.width as usize;
    exr::prelude::write_rgb_file(path, w, film.height as usize, |x, y| {
        let p = film.pixels[y * w + x];
        (p.x, p.y, p.z)
    })
    .with_context(|| format!("cannot write {}", path.display()))
}
