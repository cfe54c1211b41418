//! Phong shading (Phong 1975, Blinn's half-vector form) with shadow rays to directional and
//! point lights.

use glam::DVec3;

use crate::math::Ray;
use crate::scene::{Light, Scene};
use crate::trace_scene::TraceScene;

/// The lights used when a scene names none: a key light over the camera's shoulder and a
/// dimmer fill light from the other side.
pub fn default_lights(view_dir: DVec3, up: DVec3) -> Vec<Light> {
    let right = view_dir.cross(up).normalize_or(DVec3::X);
    vec![
        Light::Directional { towards: (-view_dir + up * 0.8 - right * 0.6).normalize(), intensity: DVec3::splat(0.85) },
        Light::Directional { towards: (-view_dir + right * 0.9 + up * 0.2).normalize(), intensity: DVec3::splat(0.3) },
    ]
}

/// Radiance arriving along `ray` (linear RGB).
pub fn radiance(ts: &TraceScene, scene: &Scene, lights: &[Light], ray: &Ray) -> DVec3 {
    let Some(hit) = ts.intersect(ray) else {
        return scene.background;
    };
    let s = ts.surface(&hit);
    let m = &scene.materials[s.material as usize];
    let view = -ray.dir.normalize();
    // Two-sided: shade the side the ray sees.
    let n = if s.normal.dot(view) < 0.0 { -s.normal } else { s.normal };
    let ng = if s.geometric_normal.dot(view) < 0.0 { -s.geometric_normal } else { s.geometric_normal };
    let eps = ts.self_epsilon();
    let origin = hit.point + ng * eps * 4.0;
    let mut c = m.diffuse * scene.ambient;
    for l in lights {
        let (wi, dist, e) = match l {
            Light::Directional { towards, intensity } => (towards.normalize(), f64::INFINITY, *intensity),
            Light::Point { position, intensity } => {
                let d = *position - hit.point;
                let r2 = d.length_squared().max(1e-300);
                (d / r2.sqrt(), r2.sqrt(), *intensity / r2)
            }
        };
        let cos = n.dot(wi);
        if cos <= 0.0 {
            continue;
        }
        let shadow = Ray::new(origin, wi).with_range(eps, dist * (1.0 - 1e-9));
        if ts.occluded(&shadow) {
            continue;
        }
        let h = (wi + view).normalize_or_zero();
        let spec = m.specular * n.dot(h).max(0.0).powf(m.shininess);
        c += e * (m.diffuse * cos + spec);
    }
    c
}
