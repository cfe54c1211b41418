//! The robust fallback: recursive de Casteljau subdivision of the patch in ray space (the
//! two ray planes and the ray parameter), culling pieces whose control-point box excludes
//! the ray, then Newton on small pieces; in the spirit of Nishita et al. 1990's Bézier
//! clipping, with halving instead of clipping. Finds every root, so silhouettes, grazing
//! rays, folds and collapsed edges get neither holes nor false hits.

use glam::{DVec2, DVec3, DVec4};

use crate::geometry::bezier_patch::BezierPatch;
use crate::geometry::rational_patch::{MAX_DEGREE, RationalPatch};
use crate::geometry::surface::{BezierSurface, PieceVisitor};
use crate::intersect::{IntersectSettings, Keep, PatchHit, RayPlanes, admissible, kept, newton};
use crate::math::edge_lengths;

const MAX_DEPTH: u32 = 64;

/// A ray lying in a surface (a line on a ruled face, seen along it) meets it everywhere along
/// that line: past this many roots of one piece the search stops, so such a ray costs a bounded
/// time instead of one root per tolerance of its length (the car body's symmetry-plane rays
/// took minutes). Pieces are searched nearest first, so the closest roots are kept.
const MAX_HITS: usize = 64;

struct Search<'a, S: BezierSurface, F: FnMut(PatchHit)> {
    patch: &'a S,
    rp: &'a RayPlanes,
    tol: f64,
    /// See [`crate::intersect::admissible`].
    guard: f64,
    newton_below: f64,
    t_min: f64,
    best: f64,
    all: bool,
    s: &'a IntersectSettings,
    hits: Vec<PatchHit>,
    /// Roots found that `keep` does not keep (they count towards [`MAX_HITS`]).
    passed: usize,
    keep: Keep<'a>,
    found: &'a mut F,
    /// The range searched and whether it is known to be a graph.
    start: ((f64, f64), (f64, f64), bool),
    /// Where the ray leaves this patch from, towards the side its origin was moved to
    /// ([`crate::trace_scene::TraceScene::leave`]).
    leaving: Option<(f64, f64)>,
}

impl<S: BezierSurface, F: FnMut(PatchHit)> PieceVisitor for Search<'_, S, F> {
    /// Searches the whole range, given in ray space as `q`.
    fn visit<Q: BezierSurface>(&mut self, q: Q) {
        let b = q.bounds();
        self.newton_below = (b.max.x - b.min.x).max(b.max.y - b.min.y) / 16.0;
        let (u, v, graph) = self.start;
        self.rec(&q, u, v, 0, graph, graph);
    }
}

/// Finds the hits of the ray on `patch` over `u x v`, closest first when `all == false`;
/// `net`, where given, is `patch`'s net restricted to `u x v`.
#[allow(clippy::too_many_arguments)]
pub fn solve<S: BezierSurface>(
    patch: &S,
    net: Option<&RationalPatch>,
    rp: &RayPlanes,
    u: (f64, f64),
    v: (f64, f64),
    graph: bool,
    tol: f64,
    guard: f64,
    (t_min, t_max): (f64, f64),
    all: bool,
    leaving: Option<(f64, f64)>,
    keep: Keep,
    s: &IntersectSettings,
    found: &mut impl FnMut(PatchHit),
) {
    crate::stats::count(crate::stats::Event::Fallback);
    let mut search = Search {
        patch,
        rp,
        tol,
        guard,
        newton_below: 0.0,
        t_min,
        best: t_max,
        all,
        s,
        hits: Vec::new(),
        passed: 0,
        keep: if all { None } else { keep },
        found,
        start: (u, v, graph),
        leaving,
    };
    match net {
        Some(net) => search.visit(net.map_points(|p| rp.to_ray_space(p))),
        None => patch.visit_piece(u, v, |p| rp.to_ray_space(p), &mut search),
    }
    let Search { mut hits, found, all, .. } = search;
    if all {
        hits.sort_by(|a, b| a.t.total_cmp(&b.t));
        hits.dedup_by(|a, b| (a.u - b.u).abs() < 1e-6 && (a.v - b.v).abs() < 1e-6);
        hits.into_iter().for_each(found);
    } else if let Some(h) = hits.into_iter().min_by(|a, b| a.t.total_cmp(&b.t)) {
        found(h);
    }
}

impl<S: BezierSurface, F: FnMut(PatchHit)> Search<'_, S, F> {
    /// Accepts a converged root after one more Newton step, so that a ray leaving its own
    /// surface at a grazing angle sees that root at `t ~ 0`, not at `tolerance / cos`.
    fn accept_polished(&mut self, root: (f64, f64), point: DVec3, shift: DVec3, steps: u32, next: (f64, f64)) {
        let (u, v, point) = newton::polish(self.patch, root, point, shift, next);
        let t = self.rp.t_of(point);
        let ok = admissible(u, v, point, self.rp, self.guard);
        if t > self.t_min && t < self.best && ok && !self.near_known(u, v) {
            self.accept(PatchHit { t, u, v, point, steps: steps + 1, fallback: true });
        }
    }

    fn accept(&mut self, h: PatchHit) {
        if !kept(self.keep, h.u, h.v) {
            self.passed += 1;
            return;
        }
        if !self.all {
            self.best = h.t;
        }
        self.hits.push(h);
    }

    /// `graph`: the piece is known to be crossed at most once (inherited by sub-pieces);
    /// `newton_failed`: Newton from its centre is known to fail.
    fn rec<Q: BezierSurface>(
        &mut self,
        q: &Q,
        u: (f64, f64),
        v: (f64, f64),
        depth: u32,
        graph: bool,
        newton_failed: bool,
    ) {
        if self.hits.len() + self.passed >= MAX_HITS {
            return;
        }
        crate::stats::count(crate::stats::Event::FallbackNode);

        let b = q.bounds();
        let tol = self.tol;
        if b.min.x > tol || b.max.x < -tol || b.min.y > tol || b.max.y < -tol {
            return;
        }
        if b.max.z <= self.t_min || b.min.z >= self.best {
            return;
        }
        // Fat lines (Sederberg & Nishita 1990): the net's extent across its own u and v
        // directions; a thin piece at a slant to the ray planes (a silhouette band) is
        // excluded here long before its box would be.
        let c = q.corners();
        for d in [(c[1] - c[0]) + (c[2] - c[3]), (c[3] - c[0]) + (c[2] - c[1])] {
            let n = DVec2::new(-d.y, d.x);
            let len = n.length();
            if len > 0.0 {
                let (lo, hi) = q.extent_along(n / len);
                if lo > tol || hi < -tol {
                    return;
                }
            }
        }
        let ext = (b.max.x - b.min.x).max(b.max.y - b.min.y);
        // Not asked of the whole piece: the caller's cone test just said it may fold, and the
        // Jacobian of a high-degree net is dear (3 x 8: ~30,000 instructions) while its halves
        // are mostly culled by the tests above (car body shadow rays: 132 -> 109 thousand
        // instructions per ray).
        let graph = graph || (depth > 0 && q.single_valued_in_ray_space());
        // A graph piece holding the point the ray leaves from is crossed only there, behind
        // the ray: the chain of ever smaller pieces around the origin ends here.
        if graph && self.leaving.is_some_and(|(lu, lv)| (u.0..=u.1).contains(&lu) && (v.0..=v.1).contains(&lv)) {
            return;
        }
        if !newton_failed && (graph || ext <= self.newton_below || depth >= MAX_DEPTH) {
            let (uc, vc) = (0.5 * (u.0 + u.1), 0.5 * (v.0 + v.1));
            let m = self.s.edge_margin;
            let r = newton::solve(self.patch, self.rp, uc, vc, tol, self.s.newton_max_steps);
            if let newton::Outcome::Converged { u: hu, v: hv, point, shift, steps, next } = r {
                let inside = hu >= u.0 - m && hu <= u.1 + m && hv >= v.0 - m && hv <= v.1 + m;
                if inside {
                    let t = self.rp.t_of(point);
                    if t > self.t_min && t < self.best {
                        self.accept_polished((hu, hv), point, shift, steps, next);
                    }
                }
                // On a graph the root found inside is the only one; elsewhere the halves
                // are searched on. (A root outside proves nothing by itself: Newton may have
                // jumped to another sheet of the polynomial's extension.)
                if inside && graph || depth >= MAX_DEPTH {
                    return;
                }
                // A root just outside a graph piece (a ray leaving its own surface, a root on
                // a neighbour): if the piece grown to reach it is still a graph, that root is
                // its only one, so this piece has none.
                let in_patch = (-m..=1.0 + m).contains(&hu) && (-m..=1.0 + m).contains(&hv);
                if graph && !inside && in_patch {
                    let (gu, gv) =
                        ((u.0.min(hu).max(0.0), u.1.max(hu).min(1.0)), (v.0.min(hv).max(0.0), v.1.max(hv).min(1.0)));
                    if self.graph_over(gu, gv) {
                        return;
                    }
                }
            }
            if ext <= tol || depth >= MAX_DEPTH {
                // The piece is within the tolerance of the ray: its centre is the hit.
                let point = self.patch.eval(uc, vc);
                let t = self.rp.t_of(point);
                if t > self.t_min && t < self.best && !self.near_known(uc, vc) {
                    self.accept(PatchHit { t, u: uc, v: vc, point, steps: 0, fallback: true });
                }
                return;
            }
        }
        // A graph's image is bounded by the image of its boundary: where the boundary does
        // not wind around the ray, the ray misses the piece.
        if graph && q.winding_number(tol) == Some(0) {
            return;
        }
        // Halve across the longer direction in ray space.
        let (len_u, len_v) = edge_lengths(&q.corners().map(|c| c.with_z(0.0)));
        let (a, b, ra, rb) = if len_u >= len_v {
            let m = 0.5 * (u.0 + u.1);
            let (a, b) = q.split_u(0.5);
            (a, b, ((u.0, m), v), ((m, u.1), v))
        } else {
            let m = 0.5 * (v.0 + v.1);
            let (a, b) = q.split_v(0.5);
            (a, b, (u, (v.0, m)), (u, (m, v.1)))
        };
        let za = a.min_z();
        let zb = b.min_z();
        if za <= zb {
            self.rec(&a, ra.0, ra.1, depth + 1, graph, false);
            self.rec(&b, rb.0, rb.1, depth + 1, graph, false);
        } else {
            self.rec(&b, rb.0, rb.1, depth + 1, graph, false);
            self.rec(&a, ra.0, ra.1, depth + 1, graph, false);
        }
    }

    /// Whether the patch over `u x v` is a graph in ray space.
    fn graph_over(&self, u: (f64, f64), v: (f64, f64)) -> bool {
        self.patch.restrict(u.0, u.1, v.0, v.1).map_points(|p| self.rp.to_ray_space(p)).single_valued_in_ray_space()
    }

    fn near_known(&self, u: f64, v: f64) -> bool {
        self.hits.iter().any(|h| (h.u - u).abs() < 1e-6 && (h.v - v).abs() < 1e-6)
    }
}

/// The winding number around the origin of the piece's boundary projected onto the ray
/// planes, or `None` where a boundary curve passes within `tol` of the origin (unsure).
pub fn winding_number(q: &BezierPatch, tol: f64) -> Option<i32> {
    let c = &q.cp;
    let edges =
        [[c[0], c[1], c[2], c[3]], [c[3], c[7], c[11], c[15]], [c[15], c[14], c[13], c[12]], [c[12], c[8], c[4], c[0]]];
    let mut w = 0;
    for e in edges {
        w += crossings(e.map(|p| (p.x, p.y)), tol, 0)?;
    }
    Some(w)
}

/// Signed crossings of the cubic `p` (2D control points) with the positive x axis, found by
/// de Casteljau subdivision: a piece whose hull misses the axis contributes nothing; a piece
/// monotone in y and wholly at x > 0 contributes its sign change.
fn crossings(p: [(f64, f64); 4], tol: f64, depth: u32) -> Option<i32> {
    let (ylo, yhi) = p.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, q| (a.0.min(q.1), a.1.max(q.1)));
    let (xlo, xhi) = p.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, q| (a.0.min(q.0), a.1.max(q.0)));
    if ylo > 0.0 || yhi < 0.0 || xhi < 0.0 {
        return Some(0);
    }
    if xlo <= tol && ylo >= -tol && yhi <= tol && xhi >= -tol {
        return None; // the curve comes within the tolerance of the ray
    }
    let inc = p[1].1 >= p[0].1 && p[2].1 >= p[1].1 && p[3].1 >= p[2].1;
    let dec = p[1].1 <= p[0].1 && p[2].1 <= p[1].1 && p[3].1 <= p[2].1;
    if xlo > 0.0 && (inc || dec) {
        // One crossing at most, counted at the half-open y = 0 (Hormann & Agathos 2001).
        return Some(signed_crossing(p[0].1, p[3].1));
    }
    if depth >= 40 {
        return None;
    }
    let lerp = |a: (f64, f64), b: (f64, f64)| ((a.0 + b.0) * 0.5, (a.1 + b.1) * 0.5);
    let (ab, bc, cd) = (lerp(p[0], p[1]), lerp(p[1], p[2]), lerp(p[2], p[3]));
    let (abc, bcd) = (lerp(ab, bc), lerp(bc, cd));
    let m = lerp(abc, bcd);
    Some(crossings([p[0], ab, abc, m], tol, depth + 1)? + crossings([m, bcd, cd, p[3]], tol, depth + 1)?)
}

/// The crossing of y = 0, half-open, by a curve monotone in y from height `a` to `b`.
fn signed_crossing(a: f64, b: f64) -> i32 {
    if a < 0.0 && b >= 0.0 {
        1
    } else if a >= 0.0 && b < 0.0 {
        -1
    } else {
        0
    }
}

/// [`crossings`] for a rational Bézier curve of any degree (homogeneous 2D points in `x, y`,
/// weight in `w`). With positive weights the curve lies in its control points' hull and
/// crosses a line no more often than their polygon does (variation diminishing), so the
/// same two tests decide on the projected control points.
pub fn rational_crossings(p: &[DVec4], tol: f64, depth: u32) -> Option<i32> {
    let n = p.len();
    let mut q = [DVec2::ZERO; MAX_DEGREE + 1];
    for (q, h) in q.iter_mut().zip(p) {
        *q = DVec2::new(h.x, h.y) / h.w;
    }
    let q = &q[..n];
    let (ylo, yhi) = q.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, q| (a.0.min(q.y), a.1.max(q.y)));
    let (xlo, xhi) = q.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, q| (a.0.min(q.x), a.1.max(q.x)));
    if ylo > 0.0 || yhi < 0.0 || xhi < 0.0 {
        return Some(0);
    }
    if xlo <= tol && ylo >= -tol && yhi <= tol && xhi >= -tol {
        return None;
    }
    let inc = q.windows(2).all(|w| w[1].y >= w[0].y);
    let dec = q.windows(2).all(|w| w[1].y <= w[0].y);
    if xlo > 0.0 && (inc || dec) {
        return Some(signed_crossing(q[0].y, q[n - 1].y));
    }
    if depth >= 40 {
        return None;
    }
    let (mut left, mut right) = ([DVec4::ZERO; MAX_DEGREE + 1], [DVec4::ZERO; MAX_DEGREE + 1]);
    crate::trim::split_into(p, 0.5, &mut left[..n], &mut right[..n]);
    Some(rational_crossings(&left[..n], tol, depth + 1)? + rational_crossings(&right[..n], tol, depth + 1)?)
}
