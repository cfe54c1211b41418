//! [`BezierSurface`]: what sub-patch splitting and ray intersection need of a Bézier patch of
//! any kind (bicubic, rational of any degree, a small rational net on the stack), and the
//! [`NormalGrid`] bounding its normals.

use glam::{DVec2, DVec3};

use crate::geometry::bernstein::restrict_grid;
use crate::geometry::bezier_patch::SurfacePoint;
use crate::math::{Aabb, inverse_bilinear, orthonormal_basis};

/// What sub-patch splitting and ray intersection need of a Bézier patch, bicubic or rational.
pub trait BezierSurface: Sized {
    fn eval(&self, u: f64, v: f64) -> DVec3;
    fn eval_derivs(&self, u: f64, v: f64) -> SurfacePoint;
    /// The patch over `[u0, u1] x [v0, v1]`, reparametrised over `[0, 1]^2`.
    fn restrict(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> Self;
    fn split_u(&self, t: f64) -> (Self, Self);
    fn split_v(&self, t: f64) -> (Self, Self);
    /// Every control point mapped by the affine map `f` (ray space, a transform).
    fn map_points(&self, f: impl Fn(DVec3) -> DVec3) -> Self;
    /// Bounds of the control points, which contain the patch.
    fn bounds(&self) -> Aabb;
    /// `S(0, 0), S(1, 0), S(1, 1), S(0, 1)`.
    fn corners(&self) -> [DVec3; 4];
    /// The degree in `u` and in `v`.
    fn degree(&self) -> [usize; 2];
    /// The control point `(i, j)` (projected, for a rational net).
    fn control_point(&self, i: usize, j: usize) -> DVec3;
    /// A bound on the patch's distance from the convex hull of its corners: see
    /// [`net_flatness`].
    fn flatness(&self) -> f64 {
        net_flatness(self.degree(), |i, j| self.control_point(i, j))
    }
    /// The Bézier coefficients of a positive multiple of `Su x Sv`, and their degree: every
    /// normal lies in the cone they span ([`NormalGrid`]).
    fn normal_grid(&self) -> NormalGrid;
    /// Given in ray space: whether the ray crosses it at most once (the Jacobian of its
    /// projection onto the ray planes has one sign).
    fn single_valued_in_ray_space(&self) -> bool;
    /// Given in ray space: the winding number of its boundary about the ray, or `None` where
    /// the boundary passes within `tol` of it.
    fn winding_number(&self, tol: f64) -> Option<i32>;
    /// The lowest ray parameter of a control point (given in ray space).
    fn min_z(&self) -> f64;
    /// The least and greatest `n . (x, y)` over the control points (given in ray space).
    fn extent_along(&self, n: DVec2) -> (f64, f64);
    /// The patch as a ruled rational net, for the exact intersector
    /// ([`crate::intersect::ruled`]), where it is one.
    fn as_ruled(&self) -> Option<&crate::geometry::rational_patch::RationalPatch> {
        None
    }
    /// Hands `visitor` the piece over `u x v` with its points mapped by the affine `f`, in
    /// the cheapest net type its degree allows (a rational net of degree up to 3 x 3 on the
    /// stack).
    fn visit_piece(&self, u: (f64, f64), v: (f64, f64), f: impl Fn(DVec3) -> DVec3, visitor: &mut impl PieceVisitor) {
        visitor.visit(self.restrict(u.0, u.1, v.0, v.1).map_points(f));
    }
}

/// What [`BezierSurface::visit_piece`] hands a piece to.
pub trait PieceVisitor {
    fn visit<Q: BezierSurface>(&mut self, piece: Q);
}

/// How far a net's control points `point(i, j)` lie from its corners' bilinear patch, which
/// lies in the corners' convex hull: every point of the patch is a convex combination of
/// control points, so it lies in that hull plus the same combination of their deviations.
/// Each control point is measured from the bilinear point it projects to along the quad's
/// normal, where that lies in the quad, else from the one at its Greville parameters
/// `(i / m, j / n)`: the uneven parametrisation of a curved piece then costs nothing.
pub fn net_flatness(deg: [usize; 2], point: impl Fn(usize, usize) -> DVec3) -> f64 {
    let [m, n] = deg;
    let c = [point(0, 0), point(m, 0), point(m, n), point(0, n)];
    let frame = (c[2] - c[0]).cross(c[3] - c[1]).try_normalize().map(orthonormal_basis);
    let mut flatness: f64 = 0.0;
    for j in 0..=n {
        for i in 0..=m {
            let p = point(i, j);
            let (s, t) = frame
                .and_then(|(e1, e2)| {
                    inverse_bilinear(c.map(|k| {
                        let d = k - p;
                        (d.dot(e1), d.dot(e2))
                    }))
                })
                .unwrap_or((i as f64 / m as f64, j as f64 / n as f64));
            flatness = flatness.max((p - c[0].lerp(c[1], s).lerp(c[3].lerp(c[2], s), t)).length());
        }
    }
    flatness
}

pub(crate) fn extent_of(points: impl Iterator<Item = DVec3>, n: DVec2) -> (f64, f64) {
    points.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        let d = n.x * p.x + n.y * p.y;
        (lo.min(d), hi.max(d))
    })
}

/// The Bézier coefficients `c` (of degree `deg`) of a positive multiple of a patch's `Su x Sv`:
/// restricted to a sub-rectangle they bound that piece's normals, so a patch's are computed
/// once for all its sub-patches.
#[derive(Clone, Debug)]
pub struct NormalGrid {
    pub c: Vec<DVec3>,
    pub deg: [usize; 2],
}

impl NormalGrid {
    /// The coefficients of the piece over `u x v`.
    pub fn restrict(&self, u: (f64, f64), v: (f64, f64)) -> NormalGrid {
        let mut c = self.c.clone();
        restrict_grid(&mut c, self.deg, u.0, u.1, v.0, v.1);
        NormalGrid { c, deg: self.deg }
    }

    pub fn cone(&self) -> (DVec3, f64) {
        crate::math::cone_of(&self.c)
    }

    /// Whether `Su x Sv` vanishes everywhere: the patch has no area (its control points
    /// coincide, or lie on one line).
    pub fn has_no_area(&self) -> bool {
        self.c.iter().all(|n| *n == DVec3::ZERO)
    }
}
