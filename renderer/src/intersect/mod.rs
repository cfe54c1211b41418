//! Ray/sub-patch intersection: Newton iteration on the ray written as two planes
//! (Kajiya 1982, "Ray tracing parametric patches"), with a robust subdivision fallback.

pub mod newton;
pub mod subdivision;

use glam::DVec3;

use crate::geometry::bezier_patch::BezierPatch;
use crate::geometry::subpatch::SubPatch;
use crate::math::{Ray, orthonormal_basis};

/// The ray as the intersection of two planes through it, with unit normals `n1` and `n2`:
/// a point `p` is on the ray where `n1 . (p - o) = n2 . (p - o) = 0`.
#[derive(Clone, Copy, Debug)]
pub struct RayPlanes {
    pub n1: DVec3,
    pub n2: DVec3,
    pub origin: DVec3,
    pub dir: DVec3,
    inv_dd: f64,
}

impl RayPlanes {
    pub fn new(ray: &Ray) -> Self {
        let (n1, n2) = orthonormal_basis(ray.dir.normalize());
        Self { n1, n2, origin: ray.origin, dir: ray.dir, inv_dd: 1.0 / ray.dir.length_squared() }
    }

    /// The ray-space coordinates of `p`: signed distances from the two planes, and the
    /// ray parameter of its projection onto the ray.
    #[inline(always)]
    pub fn to_ray_space(&self, p: DVec3) -> DVec3 {
        let q = p - self.origin;
        DVec3::new(self.n1.dot(q), self.n2.dot(q), self.dir.dot(q) * self.inv_dd)
    }

    #[inline(always)]
    pub fn t_of(&self, p: DVec3) -> f64 {
        (p - self.origin).dot(self.dir) * self.inv_dd
    }
}

/// A hit on a patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchHit {
    pub t: f64,
    pub u: f64,
    pub v: f64,
    /// The surface point `S(u, v)`.
    pub point: DVec3,
    /// Newton steps taken (on the fallback's final region where it ran).
    pub steps: u32,
    /// Whether the subdivision fallback produced this hit.
    pub fallback: bool,
}

/// Numerical settings of the intersector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntersectSettings {
    /// Newton stops when the ray-plane residual is below this times the patch's diagonal.
    pub newton_tolerance: f64,
    pub newton_max_steps: u32,
    /// Hits are accepted this far (in parameter units) outside a sub-patch's range so that
    /// hits on shared edges are never lost.
    pub edge_margin: f64,
    /// Skip Newton's fast path and always subdivide: the slow reference intersector.
    pub robust_only: bool,
}

impl Default for IntersectSettings {
    fn default() -> Self {
        Self { newton_tolerance: 1e-10, newton_max_steps: 8, edge_margin: 1e-7, robust_only: false }
    }
}

/// Intersects `ray` with the sub-patch `sub` of `patch`; `diag` is the patch's bounding
/// diagonal. Calls `found` for each hit in `(t_min, t_max)`: the closest only when
/// `all == false`, else every one.
#[allow(clippy::too_many_arguments)]
pub fn intersect_subpatch(
    patch: &BezierPatch,
    diag: f64,
    sub: &SubPatch,
    rp: &RayPlanes,
    t_min: f64,
    t_max: f64,
    all: bool,
    s: &IntersectSettings,
    found: &mut impl FnMut(PatchHit),
) {
    let tol = s.newton_tolerance * diag;
    let (u0, u1, v0, v1) = (sub.u0 as f64, sub.u1 as f64, sub.v0 as f64, sub.v1 as f64);
    let dir = rp.dir.normalize().as_vec3();
    let graph = !s.robust_only && !sub.may_fold_for(dir);
    if !s.robust_only {
        let r = newton::solve(patch, rp, 0.5 * (u0 + u1), 0.5 * (v0 + v1), tol, s.newton_max_steps);
        if let newton::Outcome::Converged { u, v, point, steps, next } = r {
            let m = s.edge_margin;
            let inside = u >= u0 - m && u <= u1 + m && v >= v0 - m && v <= v1 + m;
            // Polish before trusting t: near the ray's own origin it decides.
            let hit = if inside && rp.t_of(point) > t_min {
                let (u, v, point) = newton::polish(patch, u, v, next);
                let t = rp.t_of(point);
                (t > t_min && t < t_max).then_some(PatchHit { t, u, v, point, steps: steps + 1, fallback: false })
            } else {
                None
            };
            if graph {
                // A unique root: inside the piece and the ray's range it is the hit, else
                // there is none.
                if let Some(h) = hit {
                    found(h);
                }
                return;
            }
            if let (Some(h), false) = (hit, all) {
                // The piece may fold: only a root before this one can be closer.
                let mut closer = None;
                subdivision::solve(patch, rp, (u0, u1), (v0, v1), false, tol, t_min, h.t, false, s, &mut |c| {
                    closer = Some(c)
                });
                found(closer.unwrap_or(h));
                return;
            }
        }
    }
    subdivision::solve(patch, rp, (u0, u1), (v0, v1), graph, tol, t_min, t_max, all, s, found);
}
