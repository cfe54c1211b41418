//! Ray/sub-patch intersection: Newton iteration on the ray written as two planes
//! (Kajiya 1982, "Ray tracing parametric patches"), with a robust subdivision fallback.

pub mod newton;
pub mod ruled;
pub mod subdivision;

use glam::DVec3;

use crate::geometry::rational_patch::RationalPatch;
use crate::geometry::subpatch::SubPatch;
use crate::geometry::surface::BezierSurface;
use crate::math::{Ray, inverse_bilinear_in, orthonormal_basis};
use crate::stats::{self, Event};

/// The ray as the intersection of two planes through it, with unit normals `n1` and `n2`:
/// a point `p` is on the ray where `n1 . (p - o) = n2 . (p - o) = 0`.
#[derive(Clone, Copy, Debug)]
pub struct RayPlanes {
    pub n1: DVec3,
    pub n2: DVec3,
    pub origin: DVec3,
    pub dir: DVec3,
    pub(crate) inv_dd: f64,
    /// `1 / |dir|`, and the unit direction in single precision (for normal cones).
    pub(crate) inv_len: f64,
    pub(crate) unit: glam::Vec3,
}

impl RayPlanes {
    pub fn new(ray: &Ray) -> Self {
        let inv_len = ray.dir.length_recip();
        let unit = ray.dir * inv_len;
        let (n1, n2) = orthonormal_basis(unit);
        Self {
            n1,
            n2,
            origin: ray.origin,
            dir: ray.dir,
            inv_dd: 1.0 / ray.dir.length_squared(),
            inv_len,
            unit: unit.as_vec3(),
        }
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

/// Which hits a query wants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Query {
    /// The closest.
    Closest,
    /// Any one (shadow rays).
    Any,
    /// Every one, in no particular order.
    All,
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
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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

impl IntersectSettings {
    /// The slow reference the benches and tests measure errors against: subdivision only, to
    /// 1e-13 of the patch size.
    pub fn reference() -> Self {
        Self { newton_tolerance: 1e-13, robust_only: true, ..Default::default() }
    }
}

/// Where a closest or any-hit query may stop: the roots `(u, v)` a trim keeps (`None`: every
/// root). The search looks past the others, so a trimmed-away root never hides a kept one
/// behind it, and a kept root bounds the search as an untrimmed one does.
pub type Keep<'a> = Option<&'a dyn Fn(f64, f64) -> bool>;

#[inline]
pub(crate) fn kept(keep: Keep, u: f64, v: f64) -> bool {
    keep.is_none_or(|k| k(u, v))
}

/// Intersects `ray` with the sub-patch `sub` of `patch`, whose control net restricted to
/// `sub`'s range may be given as `net`; `diag` is the patch's bounding diagonal. Calls `found`
/// for the hits in `(t_min, t_max)` that `query` asks for: with [`Query::All`] every root, else
/// only those that `keep` keeps.
#[allow(clippy::too_many_arguments)]
pub fn intersect_subpatch<S: BezierSurface>(
    patch: &S,
    diag: f64,
    sub: &SubPatch,
    net: Option<&RationalPatch>,
    rp: &RayPlanes,
    (t_min, t_max): (f64, f64),
    query: Query,
    leaving: Option<(f64, f64)>,
    keep: Keep,
    s: &IntersectSettings,
    found: &mut impl FnMut(PatchHit),
) {
    let keep = if query == Query::All { None } else { keep };
    let tol = s.newton_tolerance * diag;
    let guard = EDGE_GUARD * s.edge_margin * diag;
    let (u0, u1, v0, v1) = (sub.u0 as f64, sub.u1 as f64, sub.v0 as f64, sub.v1 as f64);
    let graph = !s.robust_only && !sub.may_fold_for(rp.unit);
    if graph && leaving.is_some() {
        // Crossed at most once, and the ray leaves it at `leaving`: nothing else to find.
        return;
    }
    if !s.robust_only {
        let Some((su, sv)) = corner_test(sub, rp, t_min, t_max) else {
            return;
        };
        stats::count(Event::CornerPass);
        let (gu, gv) = (u0 + su * (u1 - u0), v0 + sv * (v1 - v0));
        stats::count(Event::NewtonStart);
        let r = newton::solve(patch, rp, gu, gv, tol, s.newton_max_steps);
        if r == newton::Outcome::Failed {
            stats::count(Event::NewtonFail);
            stats::count(Event::PastNewtonFailed);
        }
        if let newton::Outcome::Converged { u, v, point, shift, steps, next } = r {
            let m = s.edge_margin;
            let inside = u >= u0 - m && u <= u1 + m && v >= v0 - m && v <= v1 + m;
            // Polish before trusting t: near the ray's own origin it decides.
            let hit =
                if inside && rp.t_of(point) > t_min {
                    let (u, v, point) = newton::polish(patch, (u, v), point, shift, next);
                    let t = rp.t_of(point);
                    (t > t_min && t < t_max && admissible(u, v, point, rp, guard) && kept(keep, u, v))
                        .then_some(PatchHit { t, u, v, point, steps: steps + 1, fallback: false })
                } else {
                    None
                };

            if graph {
                // The piece's unique root, if Newton stayed near it: inside the piece and the
                // ray's range it is the hit; inside the piece but not the range, or just past
                // an edge (the neighbour's root), there is none. A root far outside is
                // another part of the patch's: Newton left this piece, whose own root (where
                // the start was poor, on a piece curved at a grazing angle) may still be
                // there.
                if let Some(h) = hit {
                    found(h);
                    return;
                }
                let far = LEFT_FAR * (u1 - u0).max(v1 - v0);
                if u >= u0 - far && u <= u1 + far && v >= v0 - far && v <= v1 + far {
                    return;
                }
                stats::count(Event::PastNewtonLeft);
                return fallback(patch, diag, sub, net, rp, (t_min, t_max), query, leaving, keep, s, graph, found);
            }
            if let (Some(h), Query::Any) = (hit, query) {
                found(h);
                return;
            }
            stats::count(if hit.is_some() { Event::PastNewtonConfirm } else { Event::PastNewtonFolding });
            if let (Some(h), Query::Closest) = (hit, query) {
                // A ruled patch's roots are known exactly: the closest kept one is the hit.
                if let Some(r) = patch.as_ruled() {
                    let mut closest = None;
                    let query = Query::Closest;
                    let solved =
                        ruled::intersect_ruled(r, diag, sub, rp, (t_min, t_max), query, leaving, keep, s, &mut |c| {
                            closest = Some(c)
                        });
                    if solved {
                        found(closest.unwrap_or(h));
                        return;
                    }
                }
                // Near a tangency a converged root may lie off the exact one along the ray by
                // about `tol / cos`: the search looks that far past it too, and a root it finds
                // there (the exact one) replaces Newton's.
                let d = patch.eval_derivs(h.u, h.v);
                let n = d.du.cross(d.dv);
                let cos = n.dot(rp.dir).abs() * rp.inv_len / n.length();
                let past = 4.0 * tol * rp.inv_len / cos;
                let mut closer = None;
                let range = (t_min, if past.is_finite() { (h.t + past).min(t_max) } else { t_max });
                subdivision::solve(
                    patch,
                    net,
                    rp,
                    (u0, u1),
                    (v0, v1),
                    false,
                    tol,
                    guard,
                    range,
                    false,
                    leaving,
                    keep,
                    s,
                    &mut |c| closer = Some(c),
                );
                found(closer.unwrap_or(h));
                return;
            }
        }
    }
    fallback(patch, diag, sub, net, rp, (t_min, t_max), query, leaving, keep, s, graph, found);
}

/// Where Newton failed or cannot be trusted alone: a ruled patch's exact roots, else
/// subdivision.
#[inline]
#[allow(clippy::too_many_arguments)]
fn fallback<S: BezierSurface>(
    patch: &S,
    diag: f64,
    sub: &SubPatch,
    net: Option<&RationalPatch>,
    rp: &RayPlanes,
    range: (f64, f64),
    query: Query,
    leaving: Option<(f64, f64)>,
    keep: Keep,
    s: &IntersectSettings,
    graph: bool,
    found: &mut impl FnMut(PatchHit),
) {
    if let Some(r) = patch.as_ruled().filter(|_| !s.robust_only)
        && ruled::intersect_ruled(r, diag, sub, rp, range, query, leaving, keep, s, found)
    {
        return;
    }
    let (tol, guard) = (s.newton_tolerance * diag, EDGE_GUARD * s.edge_margin * diag);
    let (u, v) = ((sub.u0 as f64, sub.u1 as f64), (sub.v0 as f64, sub.v1 as f64));
    subdivision::solve(patch, net, rp, u, v, graph, tol, guard, range, query == Query::All, leaving, keep, s, found);
}

/// Hits in a patch's outer edge margin closer to the ray's origin than this many margins
/// (in units of the patch size) are the ray's own edge: see [`admissible`].
pub(crate) const EDGE_GUARD: f64 = 16.0;

/// A root Newton found on a piece's patch beyond this fraction of the piece's size outside
/// it was not the piece's own (see [`intersect_subpatch`]).
const LEFT_FAR: f64 = 0.25;

/// Whether a hit may count. The edge margin lets a ray through a shared edge hit both
/// patches; but a ray that starts on a sharp edge (a crease where trimmed surfaces meet)
/// would also see the neighbour's polynomial extension a margin away from its origin.
/// A hit outside `[0, 1]^2` within `guard` of the origin is that, never a real surface: a
/// real hit on the edge lies inside one of the two patches.
#[inline]
pub fn admissible(u: f64, v: f64, point: DVec3, rp: &RayPlanes, guard: f64) -> bool {
    let outside = !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v);
    !outside || (point - rp.origin).length_squared() > guard * guard
}

/// A cheap, conservative look at a sub-patch from its corners: `None` where the ray surely
/// misses it (the piece lies within `slack` of its corners' bilinear patch, which lies in
/// the corners' convex hull), else the start value for Newton in the piece's own `[0, 1]^2`
/// from inverting that bilinear patch in ray space (Quilez's inverse bilinear).
#[inline]
pub fn corner_test(sub: &SubPatch, rp: &RayPlanes, t_min: f64, t_max: f64) -> Option<(f64, f64)> {
    let slack = sub.slack as f64;
    let mut p = [(0.0, 0.0); 4];
    let (mut tlo, mut thi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (k, c) in sub.corners.iter().enumerate() {
        let q = rp.to_ray_space(c.as_dvec3());
        p[k] = (q.x, q.y);
        tlo = tlo.min(q.z);
        thi = thi.max(q.z);
    }
    let dt = slack * rp.inv_len;
    if thi + dt <= t_min || tlo - dt >= t_max {
        return None;
    }
    // The corners' box in ray space, then a line through two corners with the other two on
    // one side and the ray beyond it.
    let (xlo, xhi) = p.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, q| (a.0.min(q.0), a.1.max(q.0)));
    let (ylo, yhi) = p.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, q| (a.0.min(q.1), a.1.max(q.1)));
    if xlo > slack || xhi < -slack || ylo > slack || yhi < -slack {
        return None;
    }
    // A ray through the corners' bilinear patch passes every line test: its inverse first.
    let start = inverse_bilinear_in(p, -0.25..=1.25);
    if let Some((s, t)) = start
        && (0.0..=1.0).contains(&s)
        && (0.0..=1.0).contains(&t)
    {
        return Some((s, t));
    }
    // (Sides scaled by the line's length: the ray is beyond it where `so^2 > slack^2 len^2`.)
    let slack2 = slack * slack;
    for (i, j, k, l) in [(0, 1, 2, 3), (1, 2, 3, 0), (2, 3, 0, 1), (3, 0, 1, 2), (0, 2, 1, 3), (1, 3, 0, 2)] {
        let (a, b) = (p[i], p[j]);
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let len2 = ex * ex + ey * ey;
        let side = |q: (f64, f64)| ex * (q.1 - a.1) - ey * (q.0 - a.0);
        let (sk, sl, so) = (side(p[k]), side(p[l]), side((0.0, 0.0)));
        let beyond = so * so > slack2 * len2 && len2 > 0.0;
        if beyond && ((sk >= 0.0 && sl >= 0.0 && so < 0.0) || (sk <= 0.0 && sl <= 0.0 && so > 0.0)) {
            return None;
        }
    }
    Some(start.map_or((0.5, 0.5), |(s, t)| (s.clamp(0.0, 1.0), t.clamp(0.0, 1.0))))
}
