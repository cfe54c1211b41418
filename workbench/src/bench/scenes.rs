//! Bench scenes: the teapot, and a large scene of flattened, transformed copies of the
//! Newell tea set (no instancing).

use std::path::PathBuf;

use anyhow::Context;
use renderer::camera::Camera;
use renderer::glam::{DMat4, DVec3};
use renderer::sampling::mix64;
use renderer::scene::{Scene, ScenePatch};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/models").join(name)
}

fn load(name: &str) -> anyhow::Result<Scene> {
    let p = data(name);
    Ok(import::load(&p).with_context(|| format!("bench data {}", p.display()))?.scene)
}

/// The 32-patch teapot in its own coordinates.
pub fn teapot() -> anyhow::Result<Scene> {
    load("teapot_newell_32patches_306verts.txt")
}

/// At least `min_patches` patches: copies of teapot, teacup and teaspoon on a grid, each
/// rotated and scaled differently, all flattened into world space.
pub fn large(min_patches: usize) -> anyhow::Result<Scene> {
    let sets = [load("teapot_dec1990.txt")?, load("teacup_dec1990.txt")?, load("teaspoon_dec1990.txt")?];
    let per_copy: usize = sets.iter().map(|s| s.patches.len()).sum();
    let copies = min_patches.div_ceil(per_copy);
    let side = (copies as f64).sqrt().ceil() as usize;
    let mut scene = Scene::default();
    for c in 0..copies {
        let (gx, gz) = ((c % side) as f64, (c / side) as f64);
        let r = mix64(c as u64 + 1);
        let angle = (r & 0xffff) as f64 / 65536.0 * std::f64::consts::TAU;
        let scale = 0.8 + ((r >> 16) & 0xff) as f64 / 255.0 * 0.4;
        for (k, set) in sets.iter().enumerate() {
            // The DEC files are y-up, about 2 units wide.
            let m = DMat4::from_translation(DVec3::new(gx * 6.0 + [0.0, 2.5, 4.2][k], 0.0, gz * 6.0))
                * DMat4::from_rotation_y(angle)
                * DMat4::from_scale(DVec3::splat(scale));
            for p in &set.patches {
                scene
                    .geometry_mut()
                    .patches
                    .push(ScenePatch { patch: p.patch.map_points(|v| m.transform_point3(v)), material: 0 });
            }
        }
    }
    Ok(scene)
}

/// The teapot filling most of the frame (about two thirds of the primary rays hit).
pub fn teapot_camera(scene: &Scene) -> Camera {
    let b = scene.bounds();
    let mut c = Camera::framing(&b, DVec3::new(1.0, -1.6, 0.9), DVec3::Z, 35.0);
    c.eye = c.target + (c.eye - c.target) * 0.62;
    c
}

/// A low view across the grid of tea sets, near ones large and far ones small.
pub fn large_camera(scene: &Scene) -> Camera {
    let b = scene.bounds();
    let c = b.center();
    Camera::look_at(DVec3::new(b.min.x - 3.0, 6.0, b.min.z - 3.0), DVec3::new(c.x, 0.0, c.z), DVec3::Y, 40.0)
}
