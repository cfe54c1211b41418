//! Tiled rendering: tiles of 16 x 16 pixels, each pixel's samples at reproducible,
//! stratified positions (the pixel's own scrambled Sobol sequence, [`owen_sobol_2d`]).
//!
//! [`render`] traces a whole still on the rayon pool. The pieces it is made of,
//! [`FrameSetup`], [`tile_rect`], [`pixel_sum`], [`trace_tile`] and [`preview_points`], are
//! shared with the progressive [`crate::session`] and its worker processes, so that a tile
//! traced anywhere gives the same bits.

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::camera::{Camera, CameraFrame};
use crate::film::{Film, to_film};
use crate::math::Ray;
use crate::pixel_aux::PixelAux;
use crate::sampling::owen_sobol_2d;
use crate::scene::{ClipPlane, Light, Scene, clip_ray};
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
    scene.camera.unwrap_or_else(|| framing(scene, 1.0))
}

/// [`scene_camera`] for an image `aspect` (width / height) wide: the scene's own camera as
/// it is (a saved view reopens exactly), else one framing the geometry in that image.
pub fn scene_camera_in(scene: &Scene, aspect: f64) -> Camera {
    scene.camera.unwrap_or_else(|| framing(scene, aspect))
}

/// The default view of the whole scene.
fn framing(scene: &Scene, aspect: f64) -> Camera {
    Camera::framing_in(&scene.bounds(), DVec3::new(1.0, 0.8, 1.6), DVec3::Y, 35.0, aspect)
}

/// The lights a scene is lit by: its own, or the default pair relative to the camera.
pub fn scene_lights(scene: &Scene, camera: &Camera) -> Vec<Light> {
    if scene.shading.lights.is_empty() {
        default_lights((camera.target - camera.eye).normalize(), camera.up.normalize())
    } else {
        scene.shading.lights.clone()
    }
}

/// Everything a frame needs besides the scene: camera rays, lights, image size, and the total
/// number of samples per pixel (one sample goes through the pixel centre, more are jittered).
#[derive(Clone, Debug)]
pub struct FrameSetup {
    pub frame: CameraFrame,
    pub lights: Vec<Light>,
    pub width: u32,
    pub height: u32,
    pub total_spp: u32,
    /// The scene's cutting planes, applied to every primary ray.
    pub clip: Vec<ClipPlane>,
}

impl FrameSetup {
    pub fn new(scene: &Scene, camera: &Camera, width: u32, height: u32, total_spp: u32) -> Self {
        Self {
            frame: camera.frame(width, height),
            lights: scene_lights(scene, camera),
            width,
            height,
            total_spp: total_spp.max(1),
            clip: scene.shading.clip_planes.clone(),
        }
    }

    /// The primary ray through image position `(x, y)`, cut by the cutting planes.
    #[inline]
    pub fn primary(&self, x: f64, y: f64) -> Ray {
        let ray = self.frame.ray(x, y);
        if self.clip.is_empty() { ray } else { clip_ray(&self.clip, ray) }
    }
}

/// A tile's pixels: `x0..x0 + w`, `y0..y0 + h`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileRect {
    pub x0: u32,
    pub y0: u32,
    pub w: u32,
    pub h: u32,
}

impl TileRect {
    pub fn pixels(&self) -> usize {
        (self.w * self.h) as usize
    }
}

/// How many tiles an image of `width x height` has, row by row from the top left.
pub fn tile_count(width: u32, height: u32) -> u32 {
    width.div_ceil(TILE) * height.div_ceil(TILE)
}

/// Tile `index` of an image of `width x height`.
pub fn tile_rect(index: u32, width: u32, height: u32) -> TileRect {
    square_rect(index, width, height, TILE)
}

/// Square `index` of side `side` of an image of `width x height`, row by row.
fn square_rect(index: u32, width: u32, height: u32, side: u32) -> TileRect {
    let tiles_x = width.div_ceil(side).max(1);
    let (x0, y0) = (index % tiles_x * side, index / tiles_x * side);
    TileRect { x0, y0, w: (x0 + side).min(width).saturating_sub(x0), h: (y0 + side).min(height).saturating_sub(y0) }
}

/// A preview's tiles are `stride` tiles wide, so each holds up to `TILE x TILE` points of its
/// grid whatever the stride (small jobs would cost more to hand out than to trace): how many
/// an image of `width x height` has...
pub fn preview_tile_count(width: u32, height: u32, stride: u32) -> u32 {
    let side = TILE * stride.max(1);
    width.div_ceil(side) * height.div_ceil(side)
}

/// ... and preview tile `index`.
pub fn preview_tile_rect(index: u32, width: u32, height: u32, stride: u32) -> TileRect {
    square_rect(index, width, height, TILE * stride.max(1))
}

/// The seed of the environment light samples for sample `i` of pixel `(x, y)`: a fresh,
/// reproducible set for every pixel and sample.
#[inline]
pub(crate) fn light_key(x: u32, y: u32, i: u32) -> u64 {
    crate::sampling::mix64(((x as u64) << 40) ^ ((y as u64) << 20) ^ i as u64 ^ 0x5eed)
}

/// The sum of the radiance of samples `start..start + count` of pixel `(x, y)`, added in
/// sample order.
#[inline]
pub fn pixel_sum(ts: &TraceScene, scene: &Scene, f: &FrameSetup, x: u32, y: u32, start: u32, count: u32) -> DVec3 {
    let mut c = DVec3::ZERO;
    for i in start..start + count {
        c += radiance(ts, scene, &f.lights, &sample_ray(f, x, y, i), light_key(x, y, i));
    }
    c
}

/// The camera ray of sample `i` of pixel `(x, y)`: through the centre when the frame has
/// one sample per pixel, otherwise [`pixel_ray`] `i`.
#[inline]
pub fn sample_ray(f: &FrameSetup, x: u32, y: u32, i: u32) -> crate::math::Ray {
    if f.total_spp == 1 { f.primary(x as f64 + 0.5, y as f64 + 0.5) } else { pixel_ray(f, x, y, i) }
}

/// The camera ray through point `k` of pixel `(x, y)`'s own Owen-scrambled Sobol sequence:
/// any first `2^m` of them are stratified over the pixel.
#[inline]
pub fn pixel_ray(f: &FrameSetup, x: u32, y: u32, k: u32) -> crate::math::Ray {
    let (jx, jy) = owen_sobol_2d(k, ((x as u64) << 32) | y as u64);
    f.primary(x as f64 + jx, y as f64 + jy)
}

/// Sums of samples `start..start + count` over a tile's pixels, row by row.
pub fn trace_tile(ts: &TraceScene, scene: &Scene, f: &FrameSetup, r: TileRect, start: u32, count: u32) -> Vec<Vec3> {
    tile_sums(r, |x, y| pixel_sum(ts, scene, f, x, y, start, count))
}

/// `sum(x, y)` over a tile's pixels, row by row, as the film stores it (any integrator's).
pub fn tile_sums(r: TileRect, sum: impl Fn(u32, u32) -> DVec3) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(r.pixels());
    for y in r.y0..r.y0 + r.h {
        for x in r.x0..r.x0 + r.w {
            out.push(to_film(sum(x, y)));
        }
    }
    out
}

/// The interactive preview's grid: one point per `stride x stride` block of the image,
/// anchored at the image's corner (so any stride from 1 to [`TILE`] works across tiles). Point
/// `(gx, gy)` is traced through the centre of pixels `gx * stride .. (gx + 1) * stride` (and
/// the same in y). Returns the grid's size for an image of `width x height`.
pub fn preview_grid(width: u32, height: u32, stride: u32) -> (u32, u32) {
    let s = stride.max(1);
    (width.div_ceil(s), height.div_ceil(s))
}

/// The grid points of [`preview_grid`] whose block starts inside tile `r`: columns and rows.
pub fn preview_points(r: TileRect, stride: u32) -> (std::ops::Range<u32>, std::ops::Range<u32>) {
    let s = stride.max(1);
    (r.x0.div_ceil(s)..(r.x0 + r.w).div_ceil(s), r.y0.div_ceil(s)..(r.y0 + r.h).div_ceil(s))
}

/// The auxiliary data of a tile's pixels, row by row.
pub fn trace_aux(ts: &TraceScene, scene: &Scene, f: &FrameSetup, r: TileRect) -> Vec<PixelAux> {
    let mut out = Vec::with_capacity(r.pixels());
    for y in r.y0..r.y0 + r.h {
        for x in r.x0..r.x0 + r.w {
            let ray = f.primary(x as f64 + 0.5, y as f64 + 0.5);
            out.push(match ts.intersect(&ray) {
                None => PixelAux::BACKGROUND,
                Some(hit) => {
                    let s = ts.surface(&hit);
                    PixelAux::at(&hit, &s, ray.dir, scene.shading.material_index(s.material))
                }
            });
        }
    }
    out
}

/// Renders the whole image; `progress(done, total)` is called after each tile.
pub fn render(
    ts: &TraceScene,
    scene: &Scene,
    camera: &Camera,
    s: &RenderSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Film {
    let spp = s.samples_per_pixel.max(1);
    let setup = FrameSetup::new(scene, camera, s.width, s.height, spp);
    let total = tile_count(s.width, s.height) as usize;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let tiles: Vec<(TileRect, Vec<Vec3>)> = (0..total as u32)
        .into_par_iter()
        .map(|t| {
            let r = tile_rect(t, s.width, s.height);
            let mut out = Vec::with_capacity(r.pixels());
            for y in r.y0..r.y0 + r.h {
                for x in r.x0..r.x0 + r.w {
                    out.push(to_film(pixel_sum(ts, scene, &setup, x, y, 0, spp) / spp as f64));
                }
            }
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n, total);
            (r, out)
        })
        .collect();
    let mut film = Film::new(s.width, s.height);
    for (r, px) in tiles {
        for (k, p) in px.into_iter().enumerate() {
            let (x, y) = (r.x0 + k as u32 % r.w, r.y0 + k as u32 / r.w);
            film.pixels[(y * s.width + x) as usize] = p;
        }
    }
    film
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::triangle::Triangle;
    use crate::scene::SceneTriangle;

    /// Two squares, at z = 0 and z = 1, seen from z = 5 straight down.
    fn stacked() -> (Scene, Camera) {
        let square = |z: f64| {
            let p = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(x, y)| DVec3::new(x, y, z));
            [[p[0], p[1], p[2]], [p[0], p[2], p[3]]].map(|v| SceneTriangle {
                uv: None,
                tri: Triangle { v },
                normals: None,
                material: 0,
            })
        };
        let triangles = [square(0.0), square(1.0)].concat();
        let cam = Camera::look_at(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, DVec3::Y, 20.0);
        (Scene::from(crate::scene::Geometry { triangles, ..Default::default() }), cam)
    }

    fn centre_depth(scene: &Scene, cam: &Camera) -> f32 {
        let ts = TraceScene::build(scene, &crate::trace_scene::GeometrySettings::default());
        let f = FrameSetup::new(scene, cam, 16, 16, 1);
        let aux = trace_aux(&ts, scene, &f, tile_rect(0, 16, 16));
        aux[8 * 16 + 8].depth
    }

    #[test]
    fn cutting_planes_clip_the_primary_ray_interval() {
        let (mut scene, cam) = stacked();
        assert!((centre_depth(&scene, &cam) - 4.0).abs() < 1e-2, "the top square is seen first");
        // Cut away what lies above z = 0.5: the lower square shows through.
        scene.shading.clip_planes = vec![ClipPlane { point: DVec3::new(0.0, 0.0, 0.5), normal: DVec3::Z }];
        assert!((centre_depth(&scene, &cam) - 5.0).abs() < 1e-2);
        // Flipped, it cuts the lower one away, and the top one is seen again.
        scene.shading.clip_planes[0].normal = -DVec3::Z;
        assert!((centre_depth(&scene, &cam) - 4.0).abs() < 1e-2);
        // A second plane cutting the rest leaves only the background.
        scene.shading.clip_planes.push(ClipPlane { point: DVec3::new(0.0, 0.0, 1.5), normal: -DVec3::Z });
        assert_eq!(centre_depth(&scene, &cam), f32::INFINITY);
        // The radiance sees the background too.
        let ts = TraceScene::build(&scene, &crate::trace_scene::GeometrySettings::default());
        let f = FrameSetup::new(&scene, &cam, 16, 16, 1);
        assert_eq!(pixel_sum(&ts, &scene, &f, 8, 8, 0, 1), scene.shading.background);
    }

    #[test]
    fn a_ray_parallel_to_a_cutting_plane_is_kept_or_cut_whole() {
        let p = ClipPlane { point: DVec3::ZERO, normal: DVec3::Z };
        let behind = p.clip(Ray::new(DVec3::new(0.0, 0.0, -1.0), DVec3::X));
        assert_eq!((behind.t_min, behind.t_max), (0.0, f64::INFINITY));
        let front = p.clip(Ray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::X));
        assert!(front.t_min > front.t_max);
        // Crossing from the front: the interval starts at the plane.
        let r = p.clip(Ray::new(DVec3::new(0.0, 0.0, 2.0), -DVec3::Z));
        assert_eq!((r.t_min, r.t_max), (2.0, f64::INFINITY));
    }
}
