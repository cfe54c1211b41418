//! The built-in scene: the 32-patch Utah teapot, turned y-up, standing on a grey ground
//! square, seen from the front right and above, lit by a key and a fill light that both
//! cast shadows on the ground.

use std::path::Path;

use glam::DVec3;
use renderer::camera::Camera;
use renderer::material::bsdf::Bsdf;
use renderer::scene::{Light, Material, Part, Scene, ScenePatch};

use crate::bezier_text::parse_newell;
use crate::shapes::square;
use crate::transform::Transform;

/// The Newell teapot (Utah format, z up), embedded byte-exact from `data/models/`.
pub const TEAPOT_NEWELL_TEXT: &str = include_str!("../../data/models/teapot_newell_32patches_306verts.txt");
/// The name error messages give the embedded teapot.
pub const TEAPOT_NEWELL_PATH: &str = "data/models/teapot_newell_32patches_306verts.txt";

/// The ground square: centre, normal, size and material (what a saved built-in scene
/// writes as its `plane`).
pub const GROUND: ([f64; 3], [f64; 3], f64, u32) = ([0.0; 3], [0.0, 1.0, 0.0], 100.0, 1);

pub fn default_scene() -> Scene {
    // The embedded file is fixed at compile time and parsed by the tests.
    let patches = parse_newell(TEAPOT_NEWELL_TEXT, Path::new(TEAPOT_NEWELL_PATH)).expect("the embedded teapot parses");
    // z up in the file: -90 degrees about x makes it y up, the bottom on y = 0.
    let z_to_y = Transform::new(DVec3::ZERO, DVec3::new(-90.0, 0.0, 0.0), DVec3::ONE).unwrap_or(Transform::IDENTITY);
    let phong = |name: &str, diffuse, specular, shininess| Material {
        name: name.into(),
        bsdf: Bsdf::Phong { diffuse, specular, shininess },
        texture: None,
    };
    let ceramic = phong("ceramic", DVec3::new(0.80, 0.42, 0.24), DVec3::splat(0.35), 80.0);
    let ground = phong("ground", DVec3::splat(0.5), DVec3::ZERO, 1.0);
    Scene {
        geometry: std::sync::Arc::new(renderer::scene::Geometry {
            patches: patches.iter().map(|p| ScenePatch { patch: z_to_y.patch(&(*p).into()), material: 0 }).collect(),
            triangles: square(GROUND.0.into(), GROUND.1.into(), GROUND.2, GROUND.3).to_vec(),
            parts: vec![
                Part {
                    name: "teapot".into(),
                    patches: std::iter::once(0..patches.len() as u32).collect(),
                    triangles: Vec::new(),
                },
                Part { name: "ground".into(), patches: Vec::new(), triangles: std::iter::once(0..2).collect() },
            ],
            ..Default::default()
        }),
        shading: renderer::scene::Shading {
            materials: vec![ceramic, ground],
            lights: vec![
                Light::Directional { towards: DVec3::new(-0.5, 1.0, 0.6).normalize(), intensity: DVec3::splat(0.9) },
                Light::Directional { towards: DVec3::new(0.8, 0.6, 0.3).normalize(), intensity: DVec3::splat(0.35) },
            ],
            background: DVec3::new(0.05, 0.06, 0.08),
            ambient: DVec3::splat(0.06),
            ..Default::default()
        },
        camera: Some(Camera::look_at(DVec3::new(3.6, 3.4, 7.6), DVec3::new(0.6, 1.35, 0.0), DVec3::Y, 35.0)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_validates_and_frames_the_teapot() {
        let s = default_scene();
        assert_eq!(s.validate(), Ok(()));
        assert_eq!((s.patches.len(), s.triangles.len(), s.shading.lights.len()), (32, 2, 2));
        // Stands on the ground: y from 0 to the lid knob at 3.15.
        let b = s.patches.iter().fold(renderer::math::Aabb::EMPTY, |b, p| b.union(p.patch.bounds()));
        assert!(b.min.y.abs() < 1e-12 && (b.max.y - 3.15).abs() < 1e-12, "{b:?}");
        // Every surface point projects inside a 4:3 frame, and the pot fills most of it.
        let c = s.camera.expect("a camera");
        let w = (c.eye - c.target).normalize();
        let u = c.up.cross(w).normalize();
        let v = w.cross(u);
        let h = (0.5 * c.fov_y.to_radians()).tan();
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for p in &s.patches {
            for k in 0..121 {
                let d = p.patch.eval((k % 11) as f64 / 10.0, (k / 11) as f64 / 10.0) - c.eye;
                let z = -d.dot(w);
                let q = DVec3::new(d.dot(u) / (z * h * 4.0 / 3.0), d.dot(v) / (z * h), 0.0);
                (lo, hi) = (lo.min(q), hi.max(q));
            }
        }
        assert!(lo.x > -0.95 && hi.x < 0.95 && lo.y > -0.95 && hi.y < 0.95, "{lo} {hi}");
        assert!(hi.x - lo.x > 1.4 && hi.y - lo.y > 1.1, "{lo} {hi}");
        // Both lights come from above, so both cast shadows onto the ground.
        for l in &s.shading.lights {
            assert!(matches!(l, Light::Directional { towards, .. } if towards.y > 0.3));
        }
    }
}
