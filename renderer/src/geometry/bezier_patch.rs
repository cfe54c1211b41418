//! Bicubic Bézier patches: evaluation, derivatives, normals and de Casteljau subdivision.

use glam::DVec3;

use crate::math::Aabb;

/// A bicubic Bézier patch `S(u, v) = sum_j B_j(v) sum_i B_i(u) P[4 j + i]` over `[0, 1]^2`:
/// the 16 control points are stored row by row, a row running along `u`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BezierPatch {
    pub cp: [DVec3; 16],
}

/// The cubic Bernstein basis at `t` and its derivative.
#[inline(always)]
pub fn bernstein3(t: f64) -> ([f64; 4], [f64; 4]) {
    let s = 1.0 - t;
    let b = [s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t];
    let d = [-3.0 * s * s, 3.0 * s * (s - 2.0 * t), 3.0 * t * (2.0 * s - t), 3.0 * t * t];
    (b, d)
}

/// Points that Bézier curves can be built from: anything with linear interpolation.
pub trait Lerp: Copy {
    fn lerp_to(self, other: Self, t: f64) -> Self;
}

impl Lerp for f64 {
    #[inline(always)]
    fn lerp_to(self, other: Self, t: f64) -> Self {
        (other - self).mul_add(t, self)
    }
}

impl Lerp for DVec3 {
    #[inline(always)]
    fn lerp_to(self, other: Self, t: f64) -> Self {
        self.lerp(other, t)
    }
}

impl Lerp for glam::DVec4 {
    /// One 4-lane fused multiply-add (glam's f64 vectors are scalar code): de Casteljau on
    /// rational nets is made of these.
    #[inline(always)]
    fn lerp_to(self, other: Self, t: f64) -> Self {
        let (a, b) = (wide::f64x4::from(self.to_array()), wide::f64x4::from(other.to_array()));
        glam::DVec4::from_array((b - a).mul_add(wide::f64x4::splat(t), a).to_array())
    }
}

impl Lerp for glam::DVec2 {
    #[inline(always)]
    fn lerp_to(self, other: Self, t: f64) -> Self {
        self.lerp(other, t)
    }
}

/// Splits the cubic `p` at `t` by de Casteljau's algorithm.
#[inline]
pub fn split_cubic<P: Lerp>(p: [P; 4], t: f64) -> ([P; 4], [P; 4]) {
    let a = p[0].lerp_to(p[1], t);
    let b = p[1].lerp_to(p[2], t);
    let c = p[2].lerp_to(p[3], t);
    let ab = a.lerp_to(b, t);
    let bc = b.lerp_to(c, t);
    let m = ab.lerp_to(bc, t);
    ([p[0], a, ab, m], [m, bc, c, p[3]])
}

/// The control points of the cubic `p` restricted to `[t0, t1]`.
#[inline]
pub fn restrict_cubic<P: Lerp>(p: [P; 4], t0: f64, t1: f64) -> [P; 4] {
    let right = if t0 > 0.0 { split_cubic(p, t0).1 } else { p };
    if t1 < 1.0 {
        let s = (t1 - t0) / (1.0 - t0);
        split_cubic(right, s).0
    } else {
        right
    }
}

/// A point with its first partial derivatives.
#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint {
    pub p: DVec3,
    pub du: DVec3,
    pub dv: DVec3,
}

/// `Su x Sv` normalized, where the surface is regular at the point.
#[inline]
pub fn unit_normal(sp: &SurfacePoint) -> Option<DVec3> {
    let n = sp.du.cross(sp.dv);
    let scale = sp.du.length_squared().max(sp.dv.length_squared());
    (n.length_squared() > 1e-18 * scale * scale && n.is_finite() && scale > 0.0).then(|| n.normalize())
}

/// The unit normal at `(u, v)`, or where the surface is degenerate there (coincident control
/// points, a pole), at the first point stepping towards the patch centre where it is regular.
pub fn regular_normal(eval: impl Fn(f64, f64) -> SurfacePoint, u: f64, v: f64) -> Option<DVec3> {
    if let Some(n) = unit_normal(&eval(u, v)) {
        return Some(n);
    }
    let mut step = 1e-6;
    while step < 0.5 {
        if let Some(n) = unit_normal(&eval(u + (0.5 - u) * step, v + (0.5 - v) * step)) {
            return Some(n);
        }
        step *= 8.0;
    }
    None
}

impl BezierPatch {
    pub fn new(cp: [DVec3; 16]) -> Self {
        Self { cp }
    }

    pub fn is_finite(&self) -> bool {
        self.cp.iter().all(|p| p.is_finite())
    }

    pub fn row(&self, j: usize) -> [DVec3; 4] {
        [self.cp[4 * j], self.cp[4 * j + 1], self.cp[4 * j + 2], self.cp[4 * j + 3]]
    }

    pub fn column(&self, i: usize) -> [DVec3; 4] {
        [self.cp[i], self.cp[4 + i], self.cp[8 + i], self.cp[12 + i]]
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.cp)
    }

    #[inline]
    pub fn eval(&self, u: f64, v: f64) -> DVec3 {
        let (bu, _) = bernstein3(u);
        let (bv, _) = bernstein3(v);
        let mut p = DVec3::ZERO;
        for (r, &b) in self.cp.chunks_exact(4).zip(&bv) {
            p += (r[0] * bu[0] + r[1] * bu[1] + r[2] * bu[2] + r[3] * bu[3]) * b;
        }
        p
    }

    /// `S`, `dS/du` and `dS/dv` at `(u, v)`.
    #[inline]
    pub fn eval_derivs(&self, u: f64, v: f64) -> SurfacePoint {
        let (bu, du) = bernstein3(u);
        let (bv, dv) = bernstein3(v);
        let mut p = DVec3::ZERO;
        let mut pu = DVec3::ZERO;
        let mut pv = DVec3::ZERO;
        for ((r, &b), &d) in self.cp.chunks_exact(4).zip(&bv).zip(&dv) {
            let c = r[0] * bu[0] + r[1] * bu[1] + r[2] * bu[2] + r[3] * bu[3];
            let cu = r[0] * du[0] + r[1] * du[1] + r[2] * du[2] + r[3] * du[3];
            p += c * b;
            pv += c * d;
            pu += cu * b;
        }
        SurfacePoint { p, du: pu, dv: pv }
    }

    /// The mixed second derivative `d^2 S / du dv`.
    pub fn eval_duv(&self, u: f64, v: f64) -> DVec3 {
        let (_, du) = bernstein3(u);
        let (_, dv) = bernstein3(v);
        let mut s = DVec3::ZERO;
        for (r, &d) in self.cp.chunks_exact(4).zip(&dv) {
            for (c, &e) in r.iter().zip(&du) {
                s += *c * (e * d);
            }
        }
        s
    }

    /// The unit normal `Su x Sv`, also where a derivative vanishes: at a collapsed edge
    /// (the teapot's lid and bottom) the vanishing derivative is replaced by its limit
    /// `(v - v_edge) Suv` (L'Hôpital); anywhere else degenerate, by the normal at a point
    /// nudged towards the patch centre. Returns `None` only for a patch of zero area.
    pub fn normal(&self, u: f64, v: f64) -> Option<DVec3> {
        let sp = self.eval_derivs(u, v);
        if let Some(n) = unit_normal(&sp) {
            return Some(n);
        }
        let duv = self.eval_duv(u, v);
        let limit = if sp.du.length_squared() < sp.dv.length_squared() {
            duv.cross(sp.dv) * if v < 0.5 { 1.0 } else { -1.0 }
        } else {
            sp.du.cross(duv) * if u < 0.5 { 1.0 } else { -1.0 }
        };
        let scale = sp.du.length_squared().max(sp.dv.length_squared());
        let lscale = duv.length_squared().max(scale);
        if limit.length_squared() > 1e-18 * lscale * lscale && limit.is_finite() {
            return Some(limit.normalize());
        }
        regular_normal(|u, v| self.eval_derivs(u, v), u, v)
    }

    /// Splits at `u = t` into the patches over `[0, t]` and `[t, 1]` in `u`.
    pub fn split_u(&self, t: f64) -> (BezierPatch, BezierPatch) {
        let mut a = [DVec3::ZERO; 16];
        let mut b = [DVec3::ZERO; 16];
        for j in 0..4 {
            let (l, r) = split_cubic(self.row(j), t);
            a[4 * j..4 * j + 4].copy_from_slice(&l);
            b[4 * j..4 * j + 4].copy_from_slice(&r);
        }
        (BezierPatch { cp: a }, BezierPatch { cp: b })
    }

    /// Splits at `v = t` into the patches over `[0, t]` and `[t, 1]` in `v`.
    pub fn split_v(&self, t: f64) -> (BezierPatch, BezierPatch) {
        let mut a = [DVec3::ZERO; 16];
        let mut b = [DVec3::ZERO; 16];
        for i in 0..4 {
            let (l, r) = split_cubic(self.column(i), t);
            for j in 0..4 {
                a[4 * j + i] = l[j];
                b[4 * j + i] = r[j];
            }
        }
        (BezierPatch { cp: a }, BezierPatch { cp: b })
    }

    /// The patch restricted to `[u0, u1] x [v0, v1]`, reparametrised over `[0, 1]^2`.
    pub fn restrict(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> BezierPatch {
        let mut rows = [DVec3::ZERO; 16];
        for j in 0..4 {
            rows[4 * j..4 * j + 4].copy_from_slice(&restrict_cubic(self.row(j), u0, u1));
        }
        let mut out = [DVec3::ZERO; 16];
        for i in 0..4 {
            let c = restrict_cubic([rows[i], rows[4 + i], rows[8 + i], rows[12 + i]], v0, v1);
            for j in 0..4 {
                out[4 * j + i] = c[j];
            }
        }
        BezierPatch { cp: out }
    }
}

const C2: [f64; 3] = [1.0, 2.0, 1.0];

const C3: [f64; 4] = [1.0, 3.0, 3.0, 1.0];

const C5: [f64; 6] = [1.0, 5.0, 10.0, 10.0, 5.0, 1.0];

/// The Bézier coefficients of `Su x Sv`, a patch of degree (5, 5): each is a positive
/// combination of products of the hodographs' control vectors (Sederberg & Meyers 1988).
pub fn normal_coefficients(p: &BezierPatch) -> [DVec3; 36] {
    let mut du = [DVec3::ZERO; 12]; // 3 x 4: du[4 * i + j], i along u
    let mut dv = [DVec3::ZERO; 12]; // 4 x 3: dv[3 * i + j], j along v
    for j in 0..4 {
        for i in 0..3 {
            du[4 * i + j] = p.cp[4 * j + i + 1] - p.cp[4 * j + i];
        }
    }
    for j in 0..3 {
        for i in 0..4 {
            dv[3 * i + j] = p.cp[4 * (j + 1) + i] - p.cp[4 * j + i];
        }
    }
    let mut n = [DVec3::ZERO; 36];
    for i in 0..3 {
        for k in 0..4 {
            let wu = C2[i] * C3[k] / C5[i + k];
            for j in 0..4 {
                for l in 0..3 {
                    let w = wu * C3[j] * C2[l] / C5[j + l];
                    n[6 * (j + l) + i + k] += du[4 * i + j].cross(dv[3 * k + l]) * w;
                }
            }
        }
    }
    n
}

/// Whether the piece `q`, given in ray space (the two ray-plane distances and the ray
/// parameter), is a graph over the ray's plane: the Jacobian `x_u y_v - x_v y_u` of its
/// projection, a Bézier polynomial of degree (5, 5), has coefficients of one sign, so the
/// ray crosses it at most once. Zero coefficients come from collapsed edges (identical
/// control points), where the Jacobian vanishes only on the boundary.
pub fn single_valued_in_ray_space(q: &BezierPatch) -> bool {
    let mut du = [(0.0f64, 0.0f64); 12]; // 3 x 4: du[4 * i + j]
    let mut dv = [(0.0f64, 0.0f64); 12]; // 4 x 3: dv[3 * i + j]
    for j in 0..4 {
        for i in 0..3 {
            let d = q.cp[4 * j + i + 1] - q.cp[4 * j + i];
            du[4 * i + j] = (d.x, d.y);
        }
    }
    for j in 0..3 {
        for i in 0..4 {
            let d = q.cp[4 * (j + 1) + i] - q.cp[4 * j + i];
            dv[3 * i + j] = (d.x, d.y);
        }
    }
    let mut n = [0.0f64; 36];
    for i in 0..3 {
        for k in 0..4 {
            let wu = C2[i] * C3[k] / C5[i + k];
            for j in 0..4 {
                let a = du[4 * i + j];
                for l in 0..3 {
                    let b = dv[3 * k + l];
                    n[6 * (j + l) + i + k] += (a.0 * b.1 - a.1 * b.0) * (wu * C3[j] * C2[l] / C5[j + l]);
                }
            }
        }
    }
    crate::geometry::bernstein::one_sign(n)
}

/// A cone bounding the normals `Su x Sv` of `p`: every normal lies in the cone spanned by
/// the nonzero [`normal_coefficients`].
pub fn normal_cone(p: &BezierPatch) -> (DVec3, f64) {
    crate::math::cone_of(&normal_coefficients(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wavy() -> BezierPatch {
        let mut cp = [DVec3::ZERO; 16];
        for j in 0..4 {
            for i in 0..4 {
                let z = ((i * 7 + j * 3) % 5) as f64 * 0.3 - 0.5;
                cp[4 * j + i] = DVec3::new(i as f64, j as f64, z);
            }
        }
        BezierPatch::new(cp)
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let p = wavy();
        let h = 1e-6;
        for &(u, v) in &[(0.1, 0.2), (0.5, 0.5), (0.9, 0.3), (0.0, 1.0)] {
            let sp = p.eval_derivs(u, v);
            let fu = (p.eval(u + h, v) - p.eval(u - h, v)) / (2.0 * h);
            let fv = (p.eval(u, v + h) - p.eval(u, v - h)) / (2.0 * h);
            assert!((sp.du - fu).length() < 1e-6, "du at {u},{v}");
            assert!((sp.dv - fv).length() < 1e-6, "dv at {u},{v}");
            let fuv = (p.eval_derivs(u, v + h).du - p.eval_derivs(u, v - h).du) / (2.0 * h);
            assert!((p.eval_duv(u, v) - fuv).length() < 1e-5);
        }
    }

    #[test]
    fn restriction_and_split_reproduce_the_surface() {
        let p = wavy();
        let r = p.restrict(0.2, 0.7, 0.1, 0.4);
        let (l, _) = p.split_u(0.6);
        for &(s, t) in &[(0.0, 0.0), (0.3, 0.8), (1.0, 1.0), (0.5, 0.25)] {
            let a = r.eval(s, t);
            let b = p.eval(0.2 + 0.5 * s, 0.1 + 0.3 * t);
            assert!((a - b).length() < 1e-12);
            assert!((l.eval(s, t) - p.eval(0.6 * s, t)).length() < 1e-12);
        }
    }

    #[test]
    fn normal_at_collapsed_edge_is_the_limit() {
        // A cone-like patch whose v = 0 row collapses to the apex.
        let mut cp = [DVec3::ZERO; 16];
        for j in 0..4 {
            for i in 0..4 {
                let a = i as f64 * 0.5;
                let r = j as f64 / 3.0;
                cp[4 * j + i] = DVec3::new(r * a.cos(), r * a.sin(), 1.0 - r);
            }
        }
        let p = BezierPatch::new(cp);
        for &u in &[0.1, 0.5, 0.9] {
            let n0 = p.normal(u, 0.0).expect("normal at the apex");
            let n1 = p.normal(u, 1e-4).expect("normal near the apex");
            assert!(n0.dot(n1) > 0.999, "u={u}: {n0} vs {n1}");
        }
    }

    #[test]
    fn cone_contains_sampled_normals() {
        let mut cp = [DVec3::ZERO; 16];
        for j in 0..4 {
            for i in 0..4 {
                let (x, y) = (i as f64 / 3.0, j as f64 / 3.0);
                cp[4 * j + i] = DVec3::new(x, y, 0.3 * (x * 2.0).sin() * y);
            }
        }
        let p = BezierPatch::new(cp);
        let (axis, sin) = normal_cone(&p);
        let cos_half = (1.0 - sin * sin).sqrt();
        for a in 0..=10 {
            for b in 0..=10 {
                let n = p.normal(a as f64 / 10.0, b as f64 / 10.0).expect("regular");
                assert!(n.dot(axis) >= cos_half - 1e-9);
            }
        }
    }
}
