//! Tiled rendering on the rayon pool: tiles of 16 x 16 pixels traced in parallel, each pixel's
//! samples jittered with reproducible random numbers.

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::camera::Camera;
use crate::film::Film;
use crate::sampling::sample_1d;
use crate::scene::{Light, Scene};
use crate::shade::{default_lights, radiance};
use crate::trace_scene::TraceScene;

pub const TILE: u32 = 16;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub samples_per_pixel: u32,
}

/// The camera a scene is seen through: its own, or one framing its geometry.
pub fn scene_camera(scene: &Scene) -> Camera {
    scene.camera.unwrap_or_else(|| Camera::framing(&scene.bounds(), DVec3::new(1.0, 0.8, 1.6), DVec3::Y, 35.0))
}

/// The lights a scene is lit by: its own, or the default pair relative to the camera.
pub fn scene_lights(scene: &Scene, camera: &Camera) -> Vec<Light> {
    if scene.lights.is_empty() {
        default_lights((camera.target - camera.eye).normalize(), camera.up.normalize())
    } else {
        scene.lights.clone()
    }
}

/// Renders the whole image; `progress(done, total)` is called after each tile.
pub fn render(
    ts: &TraceScene,
    scene: &Scene,
    camera: &Camera,
    s: &RenderSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Film {
    let frame = camera.frame(s.width, s.height);
    let lights = scene_lights(scene, camera);
    let tiles_x = s.width.div_ceil(TILE);
    let tiles_y = s.height.div_ceil(TILE);
    let total = (tiles_x * tiles_y) as usize;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let spp = s.samples_per_pixel.max(1);
    let tiles: Vec<(u32, u32, Vec<Vec3>)> = (0..tiles_x * tiles_y)
        .into_par_iter()
        .map(|t| {
            let (tx, ty) = (t % tiles_x * TILE, t / tiles_x * TILE);
            let mut out = Vec::with_capacity((TILE * TILE) as usize);
            for y in ty..(ty + TILE).min(s.height) {
                for x in tx..(tx + TILE).min(s.width) {
                    let mut c = DVec3::ZERO;
                    for i in 0..spp {
                        let (jx, jy) =
                            if spp == 1 { (0.5, 0.5) } else { (sample_1d(x, y, i, 0), sample_1d(x, y, i, 1)) };
                        let ray = frame.ray(x as f64 + jx, y as f64 + jy);
                        c += radiance(ts, scene, &lights, &ray);
                    }
                    out.push((c / spp as f64).as_vec3());
                }
            }
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n, total);
            (tx, ty, out)
        })
        .collect();
    let mut film = Film::new(s.width, s.height);
    for (tx, ty, px) in tiles {
        let w = (tx + TILE).min(s.width) - tx;
        for (k, p) in px.into_iter().enumerate() {
            let (x, y) = (tx + k as u32 % w, ty + k as u32 / w);
            film.pixels[(y * s.width + x) as usize] = p;
        }
    }
    film
}
