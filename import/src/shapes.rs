//! Built-in shapes: a square made of two triangles (ground planes).

use glam::{DVec2, DVec3};
use renderer::geometry::triangle::Triangle;
use renderer::math::orthonormal_basis;
use renderer::scene::SceneTriangle;

/// A square of edge `size` centred at `center`, facing `normal` (need not be unit, must not
/// be zero), as two triangles wound counter-clockwise seen from the normal's side.
pub fn square(center: DVec3, normal: DVec3, size: f64, material: u32) -> [SceneTriangle; 2] {
    let n = normal.normalize();
    let (t, b) = orthonormal_basis(n);
    // Keep `t x b = n` whatever the basis' handedness.
    let b = if t.cross(b).dot(n) < 0.0 { -b } else { b };
    let (t, b) = (t * (0.5 * size), b * (0.5 * size));
    let p = [center - t - b, center + t - b, center + t + b, center - t + b];
    // Texture coordinates run over the square: (0, 0) at p[0], (1, 1) at p[2].
    let q = [DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y];
    let tri = |k: [usize; 3]| SceneTriangle {
        tri: Triangle { v: k.map(|i| p[i]) },
        normals: None,
        uv: Some(k.map(|i| q[i])),
        material,
    };
    [tri([0, 1, 2]), tri([0, 2, 3])]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_faces_its_normal_and_has_its_size() {
        for n in [DVec3::Y, DVec3::NEG_Z, DVec3::new(1.0, 2.0, -0.5)] {
            let c = DVec3::new(1.0, -2.0, 3.0);
            let q = square(c, n, 4.0, 7);
            for t in &q {
                assert!((t.tri.geometric_normal() - n.normalize()).length() < 1e-12, "{n}");
                assert!(t.tri.v.iter().all(|v| (v - c).dot(n).abs() < 1e-12));
                assert_eq!(t.material, 7);
            }
            let area: f64 =
                q.iter().map(|t| 0.5 * (t.tri.v[1] - t.tri.v[0]).cross(t.tri.v[2] - t.tri.v[0]).length()).sum();
            assert!((area - 16.0).abs() < 1e-9);
        }
    }
}
