//! Object-to-world transforms: scale, then rotate about x, y, z (degrees), then translate.
//! Bézier control points transform like points (affine invariance); normals by the
//! inverse transpose. A mirroring transform keeps surfaces facing the same way by
//! reversing triangle winding and the `u` direction of patches.

use glam::{DAffine3, DMat3, DQuat, DVec3, EulerRot};
use renderer::geometry::patch::Patch;
use renderer::geometry::triangle::Triangle;
use renderer::scene::SceneTriangle;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub affine: DAffine3,
    /// Inverse transpose of the linear part, for normals.
    normal_matrix: DMat3,
    mirrors: bool,
}

impl Transform {
    pub const IDENTITY: Self = Self { affine: DAffine3::IDENTITY, normal_matrix: DMat3::IDENTITY, mirrors: false };

    /// Whether the transform mirrors (a negative determinant).
    pub fn mirrors(&self) -> bool {
        self.mirrors
    }

    /// `T * Rz * Ry * Rx * S`. Returns `None` when a scale factor is zero or anything is not
    /// finite.
    pub fn new(translate: DVec3, rotate_degrees: DVec3, scale: DVec3) -> Option<Self> {
        let r = rotate_degrees * (std::f64::consts::PI / 180.0);
        let rot = DQuat::from_euler(EulerRot::ZYX, r.z, r.y, r.x);
        Self::from_affine(DAffine3::from_scale_rotation_translation(scale, rot, translate))
    }

    pub fn from_affine(affine: DAffine3) -> Option<Self> {
        let det = affine.matrix3.determinant();
        if !(det.is_finite() && det != 0.0 && affine.translation.is_finite()) {
            return None;
        }
        let normal_matrix = affine.matrix3.inverse().transpose();
        normal_matrix.is_finite().then_some(Self { affine, normal_matrix, mirrors: det < 0.0 })
    }

    pub fn point(&self, p: DVec3) -> DVec3 {
        self.affine.transform_point3(p)
    }

    /// A unit normal (zero stays zero).
    pub fn normal(&self, n: DVec3) -> DVec3 {
        (self.normal_matrix * n).normalize_or_zero()
    }

    /// The patch moved; `u` reversed under a mirror, so that `Su x Sv` still points out.
    pub fn patch(&self, p: &Patch) -> Patch {
        let q = p.map_points(|c| self.point(c));
        if self.mirrors { q.reversed_u() } else { q }
    }

    pub fn triangle(&self, t: &SceneTriangle) -> SceneTriangle {
        let mut v = t.tri.v.map(|p| self.point(p));
        let mut normals = t.normals.map(|ns| ns.map(|n| self.normal(n)));
        let mut uv = t.uv;
        if self.mirrors {
            v.swap(1, 2);
            if let Some(ns) = normals.as_mut() {
                ns.swap(1, 2);
            }
            if let Some(uv) = uv.as_mut() {
                uv.swap(1, 2);
            }
        }
        SceneTriangle { tri: Triangle { v }, normals, uv, material: t.material }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn order_is_scale_rotate_translate() {
        // Scale 2, rotate -90 about x (z-up to y-up), move up by 1.
        let t = Transform::new(DVec3::Y, DVec3::new(-90.0, 0.0, 0.0), DVec3::splat(2.0)).unwrap_or(Transform::IDENTITY);
        assert!(close(t.point(DVec3::Z), DVec3::new(0.0, 3.0, 0.0)));
        assert!(close(t.point(DVec3::Y), DVec3::new(0.0, 1.0, -2.0)));
        // x first, then y: +90 about x takes y to z, +90 about y then takes z to x.
        let t = Transform::new(DVec3::ZERO, DVec3::new(90.0, 90.0, 0.0), DVec3::ONE).unwrap_or(Transform::IDENTITY);
        assert!(close(t.point(DVec3::Y), DVec3::X));
        assert!(Transform::new(DVec3::ZERO, DVec3::ZERO, DVec3::new(1.0, 0.0, 1.0)).is_none());
    }

    #[test]
    fn normals_use_the_inverse_transpose_and_mirrors_keep_orientation() {
        let t = Transform::new(DVec3::ZERO, DVec3::ZERO, DVec3::new(1.0, 4.0, 1.0)).unwrap_or(Transform::IDENTITY);
        // The plane x + y = 0 has normal (1, 1, 0); stretched in y it becomes 4x + y = 0.
        let n = t.normal(DVec3::new(1.0, 1.0, 0.0));
        assert!(close(n, DVec3::new(4.0, 1.0, 0.0).normalize()));
        let m = Transform::new(DVec3::ZERO, DVec3::ZERO, DVec3::new(-1.0, 1.0, 1.0)).unwrap_or(Transform::IDENTITY);
        let tri = SceneTriangle {
            tri: Triangle { v: [DVec3::ZERO, DVec3::X, DVec3::Y] },
            normals: None,
            uv: None,
            material: 0,
        };
        let out = m.triangle(&tri);
        assert!(close(out.tri.geometric_normal(), DVec3::Z));
    }
}
