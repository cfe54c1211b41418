//! A scene's patch: the paper's bicubic Bézier patch (the fast path, and most Bézier files),
//! or a rational Bézier patch of any degree (the exact pieces of CAD NURBS surfaces); and
//! [`BezierSurface`], what sub-patch splitting and intersection need of either.

use glam::{DVec2, DVec3, DVec4};

use crate::geometry::bezier_patch;
use crate::geometry::bezier_patch::{BezierPatch, SurfacePoint};
use crate::geometry::rational_patch::RationalPatch;
use crate::geometry::surface::{self, BezierSurface, PieceVisitor, extent_of};
use crate::geometry::tangent_cones;
use crate::intersect::subdivision;
use crate::math::Aabb;

// The bicubic inline: the hot path reads its control points without an indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Patch {
    Bicubic(BezierPatch),
    Rational(RationalPatch),
}

impl From<BezierPatch> for Patch {
    fn from(p: BezierPatch) -> Self {
        Patch::Bicubic(p)
    }
}

impl From<RationalPatch> for Patch {
    fn from(p: RationalPatch) -> Self {
        Patch::Rational(p)
    }
}

/// Calls `$f` on the patch inside, whichever kind it is.
macro_rules! each {
    ($self:expr, $p:ident => $e:expr) => {
        match $self {
            Patch::Bicubic($p) => $e,
            Patch::Rational($p) => $e,
        }
    };
}

impl Patch {
    #[inline]
    pub fn eval(&self, u: f64, v: f64) -> DVec3 {
        each!(self, p => p.eval(u, v))
    }

    #[inline]
    pub fn eval_derivs(&self, u: f64, v: f64) -> SurfacePoint {
        each!(self, p => p.eval_derivs(u, v))
    }

    pub fn normal(&self, u: f64, v: f64) -> Option<DVec3> {
        each!(self, p => p.normal(u, v))
    }

    pub fn bounds(&self) -> Aabb {
        each!(self, p => p.bounds())
    }

    pub fn is_finite(&self) -> bool {
        each!(self, p => p.is_finite())
    }

    /// The bicubic, if it is one.
    pub fn as_bicubic(&self) -> Option<&BezierPatch> {
        match self {
            Patch::Bicubic(b) => Some(b),
            Patch::Rational(_) => None,
        }
    }

    /// Degree in `u` and `v`.
    pub fn degree(&self) -> [usize; 2] {
        match self {
            Patch::Bicubic(_) => [3, 3],
            Patch::Rational(r) => r.deg,
        }
    }

    pub fn is_rational(&self) -> bool {
        match self {
            Patch::Bicubic(_) => false,
            Patch::Rational(r) => r.is_rational(),
        }
    }

    /// The control net as `(x, y, z, w)`, row by row along `u` (weights 1 for a bicubic).
    pub fn control_net(&self) -> Vec<DVec4> {
        match self {
            Patch::Bicubic(b) => b.cp.iter().map(|c| c.extend(1.0)).collect(),
            Patch::Rational(r) => r.cp.iter().map(|h| (h.truncate() / h.w).extend(h.w)).collect(),
        }
    }

    /// The patch with every control point mapped by the affine map `f`.
    pub fn map_points(&self, f: impl Fn(DVec3) -> DVec3) -> Patch {
        each!(self, p => BezierSurface::map_points(p, f).into())
    }

    /// The patch restricted to `[u0, u1] x [v0, v1]`, over `[0, 1]^2`.
    pub fn restrict(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> Patch {
        each!(self, p => p.restrict(u0, u1, v0, v1).into())
    }

    /// The patch with `u` running backwards.
    pub fn reversed_u(&self) -> Patch {
        match self {
            Patch::Bicubic(b) => {
                let mut cp = b.cp;
                cp.chunks_exact_mut(4).for_each(|r| r.reverse());
                Patch::Bicubic(BezierPatch::new(cp))
            }
            Patch::Rational(r) => {
                let mut cp = r.cp.clone();
                cp.chunks_exact_mut(r.deg[0] + 1).for_each(|row| row.reverse());
                Patch::Rational(RationalPatch { deg: r.deg, cp })
            }
        }
    }

    /// Bytes the renderer keeps for it.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Patch>()
            + match self {
                Patch::Bicubic(_) => 0,
                Patch::Rational(r) => r.cp.len() * std::mem::size_of::<DVec4>(),
            }
    }
}

impl BezierSurface for BezierPatch {
    #[inline]
    fn eval(&self, u: f64, v: f64) -> DVec3 {
        BezierPatch::eval(self, u, v)
    }
    #[inline]
    fn eval_derivs(&self, u: f64, v: f64) -> SurfacePoint {
        BezierPatch::eval_derivs(self, u, v)
    }
    fn restrict(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> Self {
        BezierPatch::restrict(self, u0, u1, v0, v1)
    }
    fn split_u(&self, t: f64) -> (Self, Self) {
        BezierPatch::split_u(self, t)
    }
    fn split_v(&self, t: f64) -> (Self, Self) {
        BezierPatch::split_v(self, t)
    }
    fn map_points(&self, f: impl Fn(DVec3) -> DVec3) -> Self {
        BezierPatch::new(self.cp.map(f))
    }
    fn bounds(&self) -> Aabb {
        BezierPatch::bounds(self)
    }
    fn corners(&self) -> [DVec3; 4] {
        [self.cp[0], self.cp[3], self.cp[15], self.cp[12]]
    }
    fn degree(&self) -> [usize; 2] {
        [3, 3]
    }
    fn control_point(&self, i: usize, j: usize) -> DVec3 {
        self.cp[4 * j + i]
    }
    fn normal_grid(&self) -> surface::NormalGrid {
        surface::NormalGrid { c: bezier_patch::normal_coefficients(self).to_vec(), deg: [5, 5] }
    }
    fn single_valued_in_ray_space(&self) -> bool {
        bezier_patch::single_valued_in_ray_space(self)
    }
    fn winding_number(&self, tol: f64) -> Option<i32> {
        subdivision::winding_number(self, tol)
    }
    fn min_z(&self) -> f64 {
        self.cp.iter().map(|p| p.z).fold(f64::INFINITY, f64::min)
    }
    fn extent_along(&self, n: DVec2) -> (f64, f64) {
        extent_of(self.cp.iter().copied(), n)
    }
}

impl BezierSurface for RationalPatch {
    #[inline]
    fn eval(&self, u: f64, v: f64) -> DVec3 {
        RationalPatch::eval(self, u, v)
    }
    #[inline]
    fn eval_derivs(&self, u: f64, v: f64) -> SurfacePoint {
        RationalPatch::eval_derivs(self, u, v)
    }
    fn restrict(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> Self {
        RationalPatch::restrict(self, u0, u1, v0, v1)
    }
    fn split_u(&self, t: f64) -> (Self, Self) {
        RationalPatch::split_u(self, t)
    }
    fn split_v(&self, t: f64) -> (Self, Self) {
        RationalPatch::split_v(self, t)
    }
    fn map_points(&self, f: impl Fn(DVec3) -> DVec3) -> Self {
        RationalPatch::map_points(self, f)
    }
    fn bounds(&self) -> Aabb {
        RationalPatch::bounds(self)
    }
    fn corners(&self) -> [DVec3; 4] {
        RationalPatch::corners(self)
    }
    fn degree(&self) -> [usize; 2] {
        self.deg
    }
    fn control_point(&self, i: usize, j: usize) -> DVec3 {
        self.point(i, j)
    }
    fn normal_grid(&self) -> surface::NormalGrid {
        let (c, deg) = self.normal_coefficients();
        surface::NormalGrid { c, deg }
    }
    fn single_valued_in_ray_space(&self) -> bool {
        // Above degree 3 the Jacobian's net is dear (3 x 8: ~30,000 instructions, 2 x 14 more)
        // and mostly says no where the tangent cones, linear in the net, do: the fallback
        // asks it of every piece it halves, so there the cones alone decide and a piece they
        // cannot certify is halved once more (car body, instructions of the queries alone:
        // random rays 3.21 G -> 1.14 G, shadow 289 -> 139 M, camera 79.7 -> 69.6 M). Below,
        // the unrolled Jacobian costs less than the cones' test and decides more.
        let high = self.deg[0].max(self.deg[1]) > 3;
        if high { tangent_cones::separate(self.deg, &self.cp) } else { self.jacobian_has_one_sign() }
    }
    fn winding_number(&self, tol: f64) -> Option<i32> {
        let mut w = 0;
        for edge in self.boundary() {
            w += subdivision::rational_crossings(&edge, tol, 0)?;
        }
        Some(w)
    }
    fn min_z(&self) -> f64 {
        self.points().map(|p| p.z).fold(f64::INFINITY, f64::min)
    }
    fn extent_along(&self, n: DVec2) -> (f64, f64) {
        extent_of(self.points(), n)
    }
    fn as_ruled(&self) -> Option<&RationalPatch> {
        crate::intersect::ruled::is_ruled(self).then_some(self)
    }
    fn visit_piece(&self, u: (f64, f64), v: (f64, f64), f: impl Fn(DVec3) -> DVec3, visitor: &mut impl PieceVisitor) {
        RationalPatch::visit_piece(self, u, v, f, visitor)
    }
}
