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

    /// The eight corners (bit 0 of the index picks x's end, bit 1 y's, bit 2 z's).
    pub fn corners(&self) -> [DVec3; 8] {
        std::array::from_fn(|k| {
            DVec3::new(
                if k & 1 == 0 { self.min.x } else { self.max.x },
                if k & 2 == 0 { self.min.y } else { self.max.y },
                if k & 4 == 0 { self.min.z } else { self.max.z },
            )
        })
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

/// The cone around the mean direction of `n` containing all of them (zero vectors, from
/// collapsed edges, excepted); half-angle sine 1 when they span more than a half-space.
pub fn cone_of(n: &[DVec3]) -> (DVec3, f64) {
    let scale = n.iter().map(|v| v.length()).fold(0.0, f64::max);
    if scale == 0.0 || !scale.is_finite() {
        return (DVec3::Z, 1.0);
    }
    let axis = n.iter().filter(|v| v.length() > 1e-12 * scale).map(|v| v.normalize()).sum::<DVec3>();
    if axis.length() < 1e-9 {
        return (DVec3::Z, 1.0);
    }
    let axis = axis.normalize();
    let mut min_cos: f64 = 1.0;
    for v in n {
        let l = v.length();
        if l > 1e-12 * scale {
            min_cos = min_cos.min(axis.dot(*v) / l);
        }
    }
    if min_cos <= 0.0 {
        return (axis, 1.0);
    }
    (axis, (1.0 - min_cos * min_cos).max(0.0).sqrt())
}

/// `(s, t)` with `(1-s)(1-t) p0 + s(1-t) p1 + s t p2 + (1-s) t p3 = 0`, from within
/// `[-0.25, 1.25]^2`, clamped to `[0, 1]^2`.
pub fn inverse_bilinear(p: [(f64, f64); 4]) -> Option<(f64, f64)> {
    inverse_bilinear_in(p, -0.25..=1.25).map(|(s, t)| (s.clamp(0.0, 1.0), t.clamp(0.0, 1.0)))
}

/// [`inverse_bilinear`] unclamped: a root with both `s` and `t` in `range`.
pub fn inverse_bilinear_in(p: [(f64, f64); 4], range: std::ops::RangeInclusive<f64>) -> Option<(f64, f64)> {
    let cross = |a: (f64, f64), b: (f64, f64)| a.0 * b.1 - a.1 * b.0;
    let a = p[0];
    let e = (p[1].0 - a.0, p[1].1 - a.1);
    let f = (p[3].0 - a.0, p[3].1 - a.1);
    let g = (a.0 - p[1].0 + p[2].0 - p[3].0, a.1 - p[1].1 + p[2].1 - p[3].1);
    let h = (-a.0, -a.1);
    let (k2, k1, k0) = (cross(g, f), cross(e, f) + cross(h, g), cross(h, e));
    let scale = k1.abs().max(k2.abs()).max(k0.abs());
    if !(scale > 0.0) {
        return None;
    }
    let solve_s = |t: f64| {
        let (dx, dy) = (e.0 + g.0 * t, e.1 + g.1 * t);
        if dx.abs() > dy.abs() { (h.0 - f.0 * t) / dx } else { (h.1 - f.1 * t) / dy }
    };
    let ok = |x: f64| range.contains(&x);
    let pick = |t: f64| {
        let s = solve_s(t);
        (ok(s) && ok(t) && s.is_finite()).then_some((s, t))
    };
    if k2.abs() < 1e-9 * scale {
        return pick(-k0 / k1);
    }
    let disc = k1 * k1 - 4.0 * k0 * k2;
    if disc < 0.0 {
        return None;
    }
    let w = disc.sqrt();
    pick((-k1 - w) / (2.0 * k2)).or_else(|| pick((-k1 + w) / (2.0 * k2)))
}

/// The summed lengths of the two `u` edges and of the two `v` edges between `corners` (in
/// order around the piece).
pub fn edge_lengths(c: &[DVec3; 4]) -> (f64, f64) {
    ((c[1] - c[0]).length() + (c[2] - c[3]).length(), (c[3] - c[0]).length() + (c[2] - c[1]).length())
}
