//! Rational Bézier nets of degree at most 3 x 3 held on the stack, their points projected
//! once: the pieces the subdivision fallback cuts from the conics and cubics of CAD data,
//! split and tested with every loop bound known and no allocation per piece.

use glam::{DVec2, DVec3, DVec4};

use crate::geometry::bezier_patch::{Lerp, SurfacePoint};
use crate::geometry::rational_patch::{self, RationalPatch, by_degree};
use crate::geometry::surface::NormalGrid;
use crate::geometry::surface::{BezierSurface, PieceVisitor, extent_of};
use crate::intersect::subdivision;
use crate::math::Aabb;

/// The net of a [`RationalPatch`] of degree `(M, N)`, `cp[i + (M + 1) j]`, with `pts` its
/// projected points.
#[derive(Clone, Copy, Debug)]
pub struct SmallNet<const M: usize, const N: usize> {
    cp: [DVec4; 16],
    pts: [DVec3; 16],
}

impl<const M: usize, const N: usize> SmallNet<M, N> {
    const LEN: usize = (M + 1) * (N + 1);

    fn new(cp: [DVec4; 16]) -> Self {
        let mut pts = [DVec3::ZERO; 16];
        for (p, h) in pts.iter_mut().zip(&cp[..Self::LEN]) {
            *p = h.truncate() / h.w;
        }
        Self { cp, pts }
    }

    /// The net of `p`, whose degree must be `(M, N)`.
    pub fn of(p: &RationalPatch) -> Self {
        debug_assert_eq!(p.deg, [M, N]);
        let mut cp = [DVec4::ZERO; 16];
        cp[..Self::LEN].copy_from_slice(&p.cp[..Self::LEN]);
        Self::new(cp)
    }

    fn points(&self) -> &[DVec3] {
        &self.pts[..Self::LEN]
    }

    fn point(&self, i: usize, j: usize) -> DVec3 {
        self.pts[i + (M + 1) * j]
    }

    fn to_rational(self) -> RationalPatch {
        RationalPatch { deg: [M, N], cp: self.cp[..Self::LEN].to_vec() }
    }

    /// Both halves of `n + 1` points at `stride` from `from` at `t`, by one de Casteljau pass.
    #[inline(always)]
    fn split_line(&self, a: &mut [DVec4; 16], b: &mut [DVec4; 16], from: usize, stride: usize, n: usize, t: f64) {
        let mut w = [DVec4::ZERO; 4];
        for (k, x) in w.iter_mut().enumerate().take(n + 1) {
            *x = self.cp[from + stride * k];
        }
        for k in 0..=n {
            a[from + stride * k] = w[0];
            b[from + stride * (n - k)] = w[n - k];
            for i in 0..n - k {
                w[i] = w[i].lerp_to(w[i + 1], t);
            }
        }
    }
}

/// The `n + 1` points at `stride` from `from` restricted to `[t0, t1]`, in place (de
/// Casteljau: the right part at `t0`, then the left part of that).
#[inline(always)]
fn restrict_line(cp: &mut [DVec4; 16], from: usize, stride: usize, n: usize, t0: f64, t1: f64) {
    let mut w = [DVec4::ZERO; 4];
    for (k, x) in w.iter_mut().enumerate().take(n + 1) {
        *x = cp[from + stride * k];
    }
    if t0 > 0.0 {
        for k in 1..=n {
            for i in 0..=n - k {
                w[i] = w[i].lerp_to(w[i + 1], t0);
            }
        }
    }
    if t1 < 1.0 {
        let s = (t1 - t0) / (1.0 - t0);
        for k in 1..=n {
            for i in (k..=n).rev() {
                w[i] = w[i - 1].lerp_to(w[i], s);
            }
        }
    }
    for (k, x) in w.iter().enumerate().take(n + 1) {
        cp[from + stride * k] = *x;
    }
}

impl<const M: usize, const N: usize> BezierSurface for SmallNet<M, N> {
    #[inline]
    fn eval(&self, u: f64, v: f64) -> DVec3 {
        RationalPatch::eval_fixed::<M, N>(&self.cp, u, v)
    }
    #[inline]
    fn eval_derivs(&self, u: f64, v: f64) -> SurfacePoint {
        RationalPatch::eval_derivs_fixed::<M, N>(&self.cp, u, v)
    }
    fn restrict(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> Self {
        let mut cp = self.cp;
        if u0 > 0.0 || u1 < 1.0 {
            for j in 0..=N {
                restrict_line(&mut cp, (M + 1) * j, 1, M, u0, u1);
            }
        }
        if v0 > 0.0 || v1 < 1.0 {
            for i in 0..=M {
                restrict_line(&mut cp, i, M + 1, N, v0, v1);
            }
        }
        Self::new(cp)
    }
    fn split_u(&self, t: f64) -> (Self, Self) {
        let (mut a, mut b) = (self.cp, self.cp);
        for j in 0..=N {
            self.split_line(&mut a, &mut b, (M + 1) * j, 1, M, t);
        }
        (Self::new(a), Self::new(b))
    }
    fn split_v(&self, t: f64) -> (Self, Self) {
        let (mut a, mut b) = (self.cp, self.cp);
        for i in 0..=M {
            self.split_line(&mut a, &mut b, i, M + 1, N, t);
        }
        (Self::new(a), Self::new(b))
    }
    fn map_points(&self, f: impl Fn(DVec3) -> DVec3) -> Self {
        let mut cp = self.cp;
        for (h, p) in cp.iter_mut().zip(self.points()) {
            *h = (f(*p) * h.w).extend(h.w);
        }
        Self::new(cp)
    }
    fn bounds(&self) -> Aabb {
        Aabb::from_points(self.points().iter().copied())
    }
    fn corners(&self) -> [DVec3; 4] {
        [self.point(0, 0), self.point(M, 0), self.point(M, N), self.point(0, N)]
    }
    fn degree(&self) -> [usize; 2] {
        [M, N]
    }
    fn control_point(&self, i: usize, j: usize) -> DVec3 {
        self.point(i, j)
    }
    fn normal_grid(&self) -> NormalGrid {
        self.to_rational().normal_grid()
    }
    fn single_valued_in_ray_space(&self) -> bool {
        rational_patch::jacobian_one_sign_fixed::<M, N>(&self.cp)
    }
    fn winding_number(&self, tol: f64) -> Option<i32> {
        // The boundary in order around the piece, as in [`RationalPatch::boundary`].
        let edge = |n: usize, at: &dyn Fn(usize) -> usize| {
            let mut e = [DVec4::ZERO; 4];
            for (k, x) in e.iter_mut().enumerate().take(n + 1) {
                *x = self.cp[at(k)];
            }
            e
        };
        let s = M + 1;
        let edges = [
            (edge(M, &|i| i), M),
            (edge(N, &|j| M + s * j), N),
            (edge(M, &|i| M - i + s * N), M),
            (edge(N, &|j| s * (N - j)), N),
        ];
        let mut w = 0;
        for (e, n) in &edges {
            w += subdivision::rational_crossings(&e[..=*n], tol, 0)?;
        }
        Some(w)
    }
    fn min_z(&self) -> f64 {
        self.points().iter().map(|p| p.z).fold(f64::INFINITY, f64::min)
    }
    fn extent_along(&self, n: DVec2) -> (f64, f64) {
        extent_of(self.points().iter().copied(), n)
    }
}

fn visit_small<const M: usize, const NV: usize>(
    p: &RationalPatch,
    u: (f64, f64),
    v: (f64, f64),
    f: impl Fn(DVec3) -> DVec3,
    visitor: &mut impl PieceVisitor,
) {
    visitor.visit(SmallNet::<M, NV>::of(p).restrict(u.0, u.1, v.0, v.1).map_points(f));
}

impl RationalPatch {
    /// See [`BezierSurface::visit_piece`]: a [`SmallNet`] up to degree 3 x 3.
    pub fn visit_piece(
        &self,
        u: (f64, f64),
        v: (f64, f64),
        f: impl Fn(DVec3) -> DVec3,
        visitor: &mut impl PieceVisitor,
    ) {
        by_degree!(
            self.deg,
            visit_small,
            visitor.visit(self.restrict(u.0, u.1, v.0, v.1).map_points(f)),
            self,
            u,
            v,
            f,
            visitor
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rational bicubic-by-quadratic net with uneven weights.
    fn patch() -> RationalPatch {
        let cp = (0..12)
            .map(|k| {
                let (i, j) = ((k % 4) as f64, (k / 4) as f64);
                let w = 1.0 + 0.3 * ((i * 1.7 + j * 0.9).sin()).abs();
                DVec4::new(i * w, j * w, (0.4 * i * j - 0.2 * i * i) * w, w)
            })
            .collect();
        RationalPatch::new([3, 2], cp).expect("valid net")
    }

    #[test]
    fn small_nets_split_restrict_and_test_as_the_general_patch_does() {
        let p = patch();
        let s = SmallNet::<3, 2>::of(&p);
        let close = |a: DVec3, b: DVec3| (a - b).length() < 1e-13;
        for (x, y) in [(s.split_u(0.3).0, p.split_u(0.3).0), (s.split_v(0.6).1, p.split_v(0.6).1)] {
            for (a, b) in [(0.0, 0.0), (0.2, 0.9), (1.0, 0.5)] {
                assert!(close(x.eval(a, b), y.eval(a, b)));
            }
            assert!(close(x.corners()[2], y.corners()[2]));
            assert!((x.flatness() - y.flatness()).abs() < 1e-13);
        }
        let r = s.restrict(0.1, 0.7, 0.2, 0.4);
        let g = p.restrict(0.1, 0.7, 0.2, 0.4);
        assert!(close(r.eval(0.3, 0.8), g.eval(0.3, 0.8)));
        assert!(close(r.bounds().min, g.bounds().min) && close(r.bounds().max, g.bounds().max));
        let d = r.eval_derivs(0.4, 0.6);
        let e = g.eval_derivs(0.4, 0.6);
        assert!(close(d.du, e.du) && close(d.dv, e.dv));
        // Seen from several directions, the Jacobian test and the winding number agree.
        for dir in [DVec3::Z, DVec3::X, DVec3::new(0.3, -1.0, 0.4)] {
            let (n1, n2) = crate::math::orthonormal_basis(dir.normalize());
            let f = |q: DVec3| DVec3::new(n1.dot(q), n2.dot(q), dir.dot(q));
            assert_eq!(s.map_points(f).single_valued_in_ray_space(), p.map_points(f).single_valued_in_ray_space());
            for o in [DVec3::new(1.5, 1.0, 0.0), DVec3::new(-1.0, 0.5, 0.2), DVec3::new(2.9, 1.9, 0.1)] {
                let g = |q: DVec3| f(q - o);
                assert_eq!(s.map_points(g).winding_number(1e-9), p.map_points(g).winding_number(1e-9));
            }
        }
    }
}
