//! Triangles and the watertight ray-triangle test of Woop, Benthin and Wald (JCGT 2013).

use glam::DVec3;

use crate::math::{Aabb, Ray};

/// One triangle of a mesh, its vertices in world space.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Triangle {
    pub v: [DVec3; 3],
}

/// A ray prepared for the watertight test: the axis permutation and shear constants.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f64,
    sy: f64,
    sz: f64,
}

impl WatertightRay {
    pub fn new(dir: DVec3) -> Self {
        let a = dir.abs();
        let kz = if a.x > a.y {
            if a.x > a.z { 0 } else { 2 }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        Self { kx, ky, kz, sx: dir[kx] / dir[kz], sy: dir[ky] / dir[kz], sz: 1.0 / dir[kz] }
    }
}

/// A triangle hit: distance and the barycentric coordinates of `v[1]` and `v[2]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub t: f64,
    pub b1: f64,
    pub b2: f64,
}

impl Triangle {
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.v)
    }

    pub fn geometric_normal(&self) -> DVec3 {
        (self.v[1] - self.v[0]).cross(self.v[2] - self.v[0]).normalize_or_zero()
    }

    /// Watertight intersection: edges shared by two triangles are hit by exactly one of
    /// them or by both, never by neither.
    #[inline]
    pub fn intersect(&self, ray: &Ray, wr: &WatertightRay) -> Option<TriangleHit> {
        let a = self.v[0] - ray.origin;
        let b = self.v[1] - ray.origin;
        let c = self.v[2] - ray.origin;
        let (ax, ay) = (a[wr.kx] - wr.sx * a[wr.kz], a[wr.ky] - wr.sy * a[wr.kz]);
        let (bx, by) = (b[wr.kx] - wr.sx * b[wr.kz], b[wr.ky] - wr.sy * b[wr.kz]);
        let (cx, cy) = (c[wr.kx] - wr.sx * c[wr.kz], c[wr.ky] - wr.sy * c[wr.kz]);
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let (az, bz, cz) = (wr.sz * a[wr.kz], wr.sz * b[wr.kz], wr.sz * c[wr.kz]);
        let t = (u * az + v * bz + w * cz) / det;
        if !(t >= ray.t_min && t <= ray.t_max) {
            return None;
        }
        Some(TriangleHit { t, b1: v / det, b2: w / det })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_edge_is_hit_once_or_twice_never_missed() {
        let t1 = Triangle { v: [DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0)] };
        let t2 = Triangle { v: [DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 0.0)] };
        for k in 10..=990 {
            let s = k as f64 / 1000.0;
            let p = DVec3::new(s, 1.0 - s, 1.0);
            let ray = Ray::new(p, DVec3::new(1e-3 * (s - 0.5), 0.0, -1.0));
            let wr = WatertightRay::new(ray.dir);
            let hits = t1.intersect(&ray, &wr).is_some() as u32 + t2.intersect(&ray, &wr).is_some() as u32;
            assert!(hits >= 1, "hole at s = {s}");
        }
    }
}
