//! Rays and axis-aligned boxes.

use glam::{DVec3, Vec3};

/// A ray `o + t d` with `t` in `[t_min, t_max]`, in double precision so that engineering
/// queries (`freeform trace`) keep their accuracy far from the origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub dir: DVec3,
    pub t_min: f64,
    pub t_max: f64,
}

impl Ray {
    pub fn new(origin: DVec3, dir: DVec3) -> Self {
        Self { origin, dir, t_min: 0.0, t_max: f64::INFINITY }
    }

    pub fn with_range(mut self, t_min: f64, t_max: f64) -> Self {
        self.t_min = t_min;
        self.t_max = t_max;
        self
    }

    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + self.dir * t
    }

    /// The same line with its origin moved to `o + s d` and its range by `-s`. The new origin
    /// is computed with error-free transformations (the product's error by a fused
    /// multiply-add, Knuth's two-sum), so it lies on the line to the rounding of its own
    /// coordinates however far `o` was: a ray from 1e16 keeps its hits to 1e-16 of the scene.
    pub fn advanced(&self, s: f64) -> Ray {
        let o = DVec3::from_array(std::array::from_fn(|i| {
            let (a, d) = (self.origin[i], self.dir[i]);
            let p = s * d;
            let e = s.mul_add(d, -p);
            let sum = a + p;
            let b = sum - a;
            sum + (e + ((a - (sum - b)) + (p - b)))
        }));
        Ray { origin: o, dir: self.dir, t_min: self.t_min - s, t_max: self.t_max - s }
    }
}

/// An axis-aligned box in double precision (used while building).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb { min: DVec3::splat(f64::INFINITY), max: DVec3::splat(f64::NEG_INFINITY) };

    pub fn from_points(points: impl IntoIterator<Item = DVec3>) -> Self {
        points.into_iter().fold(Self::EMPTY, |b, p| b.grow(p))
    }

    pub fn grow(self, p: DVec3) -> Self {
        Self { min: self.min.min(p), max: self.max.max(p) }
    }

    pub fn union(self, o: Aabb) -> Self {
        Self { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    pub fn center(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }

    pub fn extent(&self) -> DVec3 {
        if self.is_empty() { DVec3::ZERO } else { self.max - self.min }
    }

    pub fn diagonal(&self) -> f64 {
        self.extent().length()
    }

    pub fn surface_area(&self) -> f64 {
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    /// The box rounded outwards to single precision, so that it still contains every point
    /// of the double-precision box.
    pub fn to_f32_conservative(&self) -> (Vec3, Vec3) {
        let down = |x: f64| {
            let f = x as f32;
            if f as f64 > x { f.next_down() } else { f }
        };
        let up = |x: f64| {
            let f = x as f32;
            if (f as f64) < x { f.next_up() } else { f }
        };
        (
            Vec3::new(down(self.min.x), down(self.min.y), down(self.min.z)),
            Vec3::new(up(self.max.x), up(self.max.y), up(self.max.z)),
        )
    }
}

/// An orthonormal basis around `n` (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
pub fn orthonormal_basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), DVec3::new(b, sign + n.y * n.y * a, -n.y))
}
