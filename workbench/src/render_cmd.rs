//! `freeform render`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use clap::Args;
use renderer::render::{RenderSettings, render, scene_camera};
use renderer::trace_scene::{GeometrySettings, TraceScene};

use crate::{load_scene, output::write_image, progress};

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// Scene file (.toml), Bézier patch text file or OBJ mesh; none: the built-in teapot scene.
    pub scene: Option<PathBuf>,
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    #[arg(long, default_value_t = 480)]
    pub height: u32,
    /// Samples per pixel (jittered, reproducible).
    #[arg(long, default_value_t = 4)]
    pub spp: u32,
    /// Output image: .png (sRGB) or .exr (linear).
    #[arg(long, default_value = "render.png")]
    pub out: PathBuf,
}

pub fn run(a: &RenderArgs) -> anyhow::Result<()> {
    if a.width == 0 || a.height == 0 || a.width > 1 << 15 || a.height > 1 << 15 {
        bail!("the image size {}x{} is out of range (1 to 32768)", a.width, a.height);
    }
    let scene = load_scene(a.scene.as_deref())?;
    scene.validate()?;
    let t0 = Instant::now();
    let ts = TraceScene::build(&scene, &GeometrySettings::default());
    let build = t0.elapsed().as_secs_f64();
    let settings = RenderSettings { width: a.width, height: a.height, samples_per_pixel: a.spp };
    let pb = progress::bar(0, "rendering");
    let t1 = Instant::now();
    let film = render(&ts, &scene, &scene_camera(&scene), &settings, &|done, total| {
        pb.set_length(total as u64);
        pb.set_position(done as u64);
    });
    pb.finish_and_clear();
    let secs = t1.elapsed().as_secs_f64();
    write_image(&film, &a.out)?;
    eprintln!(
        "{}: {}x{} at {} spp; {} patches -> {} sub-patches, {} triangles; build {:.3} s, render {:.3} s",
        a.out.display(),
        a.width,
        a.height,
        a.spp,
        ts.stats.patches,
        ts.stats.subpatches,
        ts.stats.triangles,
        build,
        secs
    );
    Ok(())
}
