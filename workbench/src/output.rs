//! Image output: PNG as tone-mapped 8-bit sRGB, OpenEXR as linear 32-bit float RGB.

use std::path::Path;

use anyhow::{Context, bail};
use renderer::film::Film;
use renderer::tonemap::ToneMap;

/// Writes the film as PNG or EXR by the extension, through a temporary file beside `path`
/// renamed into place once complete: a full disk or a dead writer leaves no truncated image and
/// is an error, never a success.
pub fn write_image(film: &Film, path: &Path, tone: &ToneMap) -> anyhow::Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let name = path.file_name().map_or_else(|| "image".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let written = match ext.as_deref() {
        Some("png") => write_png(film, &tmp, tone),
        Some("exr") => write_exr(film, &tmp),
        _ => bail!("{}: the output must end in .png or .exr", path.display()),
    }
    .and_then(|()| {
        std::fs::File::open(&tmp).and_then(|f| f.sync_all()).context("cannot flush it to the disk")?;
        std::fs::rename(&tmp, path).context("cannot move it into place")
    });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written.with_context(|| format!("cannot write {}", path.display()))
}

pub fn write_png(film: &Film, path: &Path, tone: &ToneMap) -> anyhow::Result<()> {
    // Encoded in memory, then one checked write.
    let mut bytes = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut bytes),
        &tone.to_srgb8(&film.pixels),
        film.width,
        film.height,
        image::ExtendedColorType::Rgb8,
    )
    .context("cannot encode the PNG")?;
    Ok(std::fs::write(path, bytes)?)
}

pub fn write_exr(film: &Film, path: &Path) -> anyhow::Result<()> {
    let w = film.width as usize;
    exr::prelude::write_rgb_file(path, w, film.height as usize, |x, y| {
        let p = film.pixels[y * w + x];
        (p.x, p.y, p.z)
    })
    .with_context(|| format!("cannot write {}", path.display()))
}
