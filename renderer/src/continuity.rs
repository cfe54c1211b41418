//! The continuity check across patch edges (issue 21, item 2): every pair of patch edges
//! that lie on each other is sampled, and at each sample the position gap (G0), the kink
//! angle (G1) and the difference of the normal curvatures across the edge (G2) are measured
//! from the exact derivatives ([`crate::geometry::jet`]).
//!
//! Edges are the patches' own boundaries: the knot lines inside a NURBS surface (which
//! show its internal continuity) and the seams between surfaces whose boundaries are patch
//! edges (Bézier patch models, untrimmed NURBS, and trimmed faces whose trim runs along
//! their surface's patch edges). A sample counts where the trims keep the surface just
//! inside both patches, so a patch edge that a trim curve follows with the patch cut away
//! is no seam. Left out: collapsed edges (shorter than twice the search radius, which would
//! lie on every edge passing them) and the edges of slivers (patches narrower across an
//! edge than that, whose two sides would lie on each other and on both neighbours). The
//! seam between two trimmed faces along a trim curve that cuts through their patches is not
//! sampled.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};

use glam::DVec3;
use rayon::prelude::*;

use crate::analysis::normal_curvature;
use crate::geometry::jet::SurfaceJet;
use crate::geometry::patch::Patch;
use crate::math::Aabb;
use crate::scene::Geometry;
use crate::trace_scene::TraceScene;
use crate::trim::TrimState;
use crate::trim::prepared::PreparedTrims;

/// Samples along each edge.
const SAMPLES: usize = 12;

/// Kept samples a pair needs to count as a seam (one alone is a corner the trims touch).
const MIN_SAMPLES: usize = 2;

/// One of a patch's four edges: `u = 0`, `u = 1`, `v = 0`, `v = 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EdgeId {
    pub patch: u32,
    pub side: u8,
}

impl EdgeId {
    /// The edge's `(u, v)` at parameter `t` along it.
    pub fn uv(self, t: f64) -> (f64, f64) {
        self.across(t, 0.0)
    }

    /// The `(u, v)` at `t` along the edge and `w` across the patch (`w = 0` on the edge,
    /// `w = 1` on the opposite edge).
    pub fn across(self, t: f64, w: f64) -> (f64, f64) {
        match self.side {
            0 => (w, t),
            1 => (1.0 - w, t),
            2 => (t, w),
            _ => (t, 1.0 - w),
        }
    }

    pub fn name(self) -> &'static str {
        ["u=0", "u=1", "v=0", "v=1"][self.side as usize & 3]
    }

    /// The partial derivative along the edge.
    fn tangent(self, j: &SurfaceJet) -> DVec3 {
        if self.side < 2 { j.dv } else { j.du }
    }

    /// The partial derivative across the edge, pointing into the patch.
    fn inward(self, j: &SurfaceJet) -> DVec3 {
        match self.side {
            0 => j.du,
            1 => -j.du,
            2 => j.dv,
            _ => -j.dv,
        }
    }
}

/// Two edges that lie on each other, with their worst measures over the samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SharedEdge {
    pub a: EdgeId,
    pub b: EdgeId,
    /// The largest gap, kink angle (degrees) and curvature difference (1 / length).
    pub g0: f64,
    pub g1: f64,
    pub g2: f64,
    /// Where the worst G1 (else G0) sample lies, and the samples measured.
    pub at: DVec3,
    pub samples: usize,
    /// The stretch of edge `a` (its parameters) that the measured samples cover.
    pub span: (f64, f64),
}

/// Tolerances: the gap in model units, the normal angle in degrees, the curvature
/// difference in 1 / length (`None`: reported, never failed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    pub g0: f64,
    pub g1: f64,
    pub g2: Option<f64>,
}

impl SharedEdge {
    /// Which of G0, G1, G2 exceed `tol`.
    pub fn fails(&self, tol: &Tolerances) -> [bool; 3] {
        [self.g0 > tol.g0, self.g1 > tol.g1, tol.g2.is_some_and(|t| self.g2 > t)]
    }

    /// How far past its tolerance the worst measure is (a ratio; above 1 fails).
    pub fn severity(&self, tol: &Tolerances) -> f64 {
        let g2 = tol.g2.map_or(0.0, |t| self.g2 / t.max(1e-300));
        (self.g0 / tol.g0.max(1e-300)).max(self.g1 / tol.g1.max(1e-300)).max(g2)
    }

    /// Points along the measured stretch of edge `a` (`n + 1` of them), to draw or frame it.
    pub fn polyline(&self, geometry: &Geometry, n: usize) -> Vec<DVec3> {
        let Some(p) = geometry.patches.get(self.a.patch as usize) else { return Vec::new() };
        let n = n.max(1);
        (0..=n)
            .map(|i| {
                let t = self.span.0 + (self.span.1 - self.span.0) * i as f64 / n as f64;
                let (u, v) = self.a.uv(t);
                p.patch.eval(u, v)
            })
            .collect()
    }
}

/// The report: every shared edge found, worst first (by how far past its tolerance).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    pub edges: Vec<SharedEdge>,
    /// Edges considered (of patches with area) and the search radius for "lying on".
    pub edges_considered: usize,
    /// Edges left out: collapsed (shorter than twice the search radius: a pole, or a point
    /// every edge near it would "lie on") and of slivers (patches narrower across the edge
    /// than twice the search radius, whose opposite edges lie on each other).
    pub collapsed: usize,
    pub slivers: usize,
    pub near: f64,
}

impl Report {
    /// Sorted by the largest ratio of a measure to its tolerance.
    pub fn sort_worst_first(&mut self, tol: &Tolerances) {
        self.edges.sort_by(|x, y| y.severity(tol).total_cmp(&x.severity(tol)));
    }

    pub fn failing(&self, tol: &Tolerances) -> usize {
        self.edges.iter().filter(|e| e.fails(tol).contains(&true)).count()
    }
}

struct EdgeSamples {
    id: EdgeId,
    points: Vec<DVec3>,
    lo: DVec3,
    hi: DVec3,
}

enum EdgeKind {
    Edge(EdgeSamples),
    Collapsed,
    Sliver,
}

/// Edge `id` of `p` sampled, or why it is left out.
fn sample_edge(p: &Patch, id: EdgeId, near: f64) -> EdgeKind {
    let points: Vec<DVec3> = (0..=SAMPLES)
        .map(|i| {
            let (u, v) = id.uv(i as f64 / SAMPLES as f64);
            p.eval(u, v)
        })
        .collect();
    let length: f64 = points.windows(2).map(|w| (w[1] - w[0]).length()).sum();
    if !(length > 2.0 * near) || !length.is_finite() {
        return EdgeKind::Collapsed;
    }
    // The patch's width across the edge: how far its points a quarter, half and all the
    // way across lie from the edge's.
    let mut width = 0.0f64;
    for (i, q) in points.iter().enumerate() {
        for w in [0.25, 0.5, 1.0] {
            let (u, v) = id.across(i as f64 / SAMPLES as f64, w);
            width = width.max((p.eval(u, v) - *q).length());
        }
    }
    if !(width > 2.0 * near) {
        return EdgeKind::Sliver;
    }
    let (lo, hi) = points.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), q| (a.min(*q), b.max(*q)));
    EdgeKind::Edge(EdgeSamples { id, points, lo: lo - near, hi: hi + near })
}

/// The closest point of edge `e` of `p` to `q`: its parameter and distance (a fine sampling,
/// then Newton on `|C(t) - q|^2` along the edge).
fn project(p: &Patch, e: EdgeId, q: DVec3) -> (f64, f64) {
    let c = |t: f64| {
        let (u, v) = e.uv(t);
        let d = p.eval_derivs(u, v);
        (d.p, if e.side < 2 { d.dv } else { d.du })
    };
    let mut best = (0.0, f64::INFINITY);
    for k in 0..=64 {
        let t = k as f64 / 64.0;
        let d = (c(t).0 - q).length();
        if d < best.1 {
            best = (t, d);
        }
    }
    let mut t = best.0;
    for _ in 0..20 {
        let (x, dx) = c(t);
        // One Gauss-Newton step of (C - q) . C' = 0.
        let step = (x - q).dot(dx) / dx.length_squared().max(1e-300);
        let next = (t - step).clamp(0.0, 1.0);
        if (next - t).abs() < 1e-15 {
            break;
        }
        t = next;
    }
    let d = (c(t).0 - q).length();
    if d < best.1 { (t, d) } else { best }
}

/// Whether the trims keep the surface beside edge `e` at `t` (just inside the patch: on the
/// edge itself, a trim curve that runs along it counts as kept whichever side it keeps).
fn kept(trims: &PreparedTrims, e: EdgeId, t: f64) -> bool {
    let (u, v) = e.across(t, INSIDE);
    trims.state(e.patch as usize, u, v) != TrimState::Trimmed
}

/// How far inside a patch (of its parameter range) [`kept`] looks.
const INSIDE: f64 = 1e-3;

/// The box of the patches as traced: their sub-patches that the trims keep (a trimmed
/// surface's cut-away reach does not count), without the triangles (a scene's ground plane
/// is no part of the design); the scene's bounds where there are no patches. The scale of
/// the default tolerances, and of the highlight lines' plane.
pub fn patch_box(ts: &TraceScene) -> Aabb {
    let b = ts.subpatches.iter().fold(Aabb::EMPTY, |b, s| {
        let c = Aabb::from_points(s.corners.iter().map(|c| c.as_dvec3()));
        b.union(Aabb { min: c.min - s.slack as f64, max: c.max + s.slack as f64 })
    });
    if b.is_empty() { ts.bounds } else { b }
}

/// Checks every pair of patch edges of `geometry` that lie within `near` of each other
/// (model units; a larger gap is an opening, not a seam) over their length.
pub fn check(geometry: &Geometry, trims: &PreparedTrims, near: f64) -> Report {
    check_cancellable(geometry, trims, near, &AtomicBool::new(false)).unwrap_or_default()
}

/// [`check`] on all threads, giving up (`None`) once `cancel` is set.
pub fn check_cancellable(geometry: &Geometry, trims: &PreparedTrims, near: f64, cancel: &AtomicBool) -> Option<Report> {
    let patches: Vec<&Patch> = geometry.patches.iter().map(|p| &p.patch).collect();
    let sampled: Vec<EdgeKind> = (0..patches.len() * 4)
        .into_par_iter()
        .map(|k| sample_edge(patches[k / 4], EdgeId { patch: (k / 4) as u32, side: (k % 4) as u8 }, near))
        .collect();
    let (mut collapsed, mut slivers) = (0, 0);
    let mut edges = Vec::new();
    for e in sampled {
        match e {
            EdgeKind::Edge(e) => edges.push(e),
            EdgeKind::Collapsed => collapsed += 1,
            EdgeKind::Sliver => slivers += 1,
        }
    }
    if cancel.load(Ordering::Relaxed) {
        return None;
    }
    // A hash grid over the edges' boxes, cells the median edge box's size.
    let mut sizes: Vec<f64> = edges.iter().map(|e| (e.hi - e.lo).max_element()).collect();
    sizes.sort_by(f64::total_cmp);
    let cell = sizes.get(sizes.len() / 2).copied().unwrap_or(1.0).max(1e-300);
    let key = |p: DVec3| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64, (p.z / cell).floor() as i64);
    let cells = |e: &EdgeSamples| {
        let (a, b) = (key(e.lo), key(e.hi));
        let n = (b.0 - a.0 + 1) * (b.1 - a.1 + 1) * (b.2 - a.2 + 1);
        (n <= 4096)
            .then(|| (a.0..=b.0).flat_map(move |x| (a.1..=b.1).flat_map(move |y| (a.2..=b.2).map(move |z| (x, y, z)))))
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    for (i, e) in edges.iter().enumerate() {
        for c in cells(e).into_iter().flatten() {
            grid.entry(c).or_default().push(i as u32);
        }
    }
    // Each pair once, from its lower index; measured from the edge whose samples all lie on
    // the other (the shorter one of a partial overlap).
    let found: Vec<Vec<SharedEdge>> = (0..edges.len())
        .into_par_iter()
        .map(|i| {
            if cancel.load(Ordering::Relaxed) {
                return Vec::new();
            }
            let ea = &edges[i];
            let mut candidates: Vec<u32> = cells(ea)
                .into_iter()
                .flatten()
                .flat_map(|c| grid.get(&c).into_iter().flatten().copied())
                .filter(|&j| j as usize > i)
                .collect();
            candidates.sort_unstable();
            candidates.dedup();
            candidates
                .into_iter()
                .filter_map(|j| {
                    let eb = &edges[j as usize];
                    let overlap = ea.lo.cmple(eb.hi).all() && eb.lo.cmple(ea.hi).all();
                    if !overlap {
                        return None;
                    }
                    measure(&patches, trims, ea, eb, near).or_else(|| measure(&patches, trims, eb, ea, near))
                })
                .collect()
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return None;
    }
    let edges_considered = edges.len();
    Some(Report { edges: found.into_iter().flatten().collect(), edges_considered, collapsed, slivers, near })
}

/// The measures of edge `b` against `a`, if they lie on each other: every sample of `a`'s
/// interior within `near` of `b`, most of them inside `b`'s span, at least [`MIN_SAMPLES`]
/// kept by both trims.
///
/// The kink (G1) is the angle between the surface leaving the edge into `a` and the
/// continuation of the surface arriving from `b` (the directions across the edge in each
/// tangent plane): it needs no agreement of the patches' normals, and a fold back onto
/// itself (a knife edge) reads 180 degrees rather than 0.
fn measure(
    patches: &[&Patch],
    trims: &PreparedTrims,
    a: &EdgeSamples,
    b: &EdgeSamples,
    near: f64,
) -> Option<SharedEdge> {
    let (pa, pb) = (patches[a.id.patch as usize], patches[b.id.patch as usize]);
    let mut r = SharedEdge {
        a: a.id,
        b: b.id,
        g0: 0.0,
        g1: 0.0,
        g2: 0.0,
        at: a.points[SAMPLES / 2],
        samples: 0,
        span: (1.0, 0.0),
    };
    let mut inside = 0;
    for i in 1..SAMPLES {
        let ta = i as f64 / SAMPLES as f64;
        let q = a.points[i];
        let (tb, d) = project(pb, b.id, q);
        if d > near {
            return None;
        }
        if tb <= 1e-6 || tb >= 1.0 - 1e-6 {
            continue; // beyond b's ends: the edges overlap only in part
        }
        inside += 1;
        let (uva, uvb) = (a.id.uv(ta), b.id.uv(tb));
        if !kept(trims, a.id, ta) || !kept(trims, b.id, tb) {
            continue;
        }
        let (ja, jb) = (pa.eval_jet(uva.0, uva.1), pb.eval_jet(uvb.0, uvb.1));
        let t = a.id.tangent(&ja).normalize_or_zero();
        let off = |w: DVec3| (w - t * w.dot(t)).normalize_or_zero();
        let (da, db) = (off(a.id.inward(&ja)), off(b.id.inward(&jb)));
        if t == DVec3::ZERO || da == DVec3::ZERO || db == DVec3::ZERO {
            continue;
        }
        let g1 = da.cross(-db).length().atan2(da.dot(-db)).to_degrees(); // no acos cancellation near 0
        // The normal curvature across the edge on each side, for normals oriented alike
        // (each the edge's tangent crossed with the direction the surface continues in).
        let (na, nb) = (t.cross(da), t.cross(-db));
        let g2 = match (normal_curvature(&ja, na, da), normal_curvature(&jb, nb, db)) {
            (Some(x), Some(y)) => (x - y).abs(),
            _ => 0.0,
        };
        r.samples += 1;
        if g1 > r.g1 || (r.g1 == 0.0 && d > r.g0) {
            r.at = q;
        }
        r.g0 = r.g0.max(d);
        r.g1 = r.g1.max(g1);
        r.g2 = r.g2.max(g2);
        let step = 1.0 / SAMPLES as f64;
        r.span = (r.span.0.min((ta - step).max(0.0)), r.span.1.max((ta + step).min(1.0)));
    }
    (inside * 2 >= SAMPLES - 1 && r.samples >= MIN_SAMPLES).then_some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bezier_patch::BezierPatch;
    use crate::scene::ScenePatch;
    use crate::trace_scene::{GeometrySettings, TraceScene};
    use crate::trim::{PatchTrim, TrimLoop, TrimSurface};
    use glam::DVec2;

    /// A wavy bicubic over `[0, 2] x [0, 1]`, split at u = 1/2: two patches joined with
    /// every derivative equal (G2 and beyond).
    fn g2_pair(offset: DVec3) -> [BezierPatch; 2] {
        let mut cp = [DVec3::ZERO; 16];
        for j in 0..4 {
            for i in 0..4 {
                let (x, y) = (2.0 * i as f64 / 3.0, j as f64 / 3.0);
                cp[4 * j + i] = offset + DVec3::new(x, y, 0.3 * (2.0 * x).sin() * (1.0 + y));
            }
        }
        let (l, r) = BezierPatch::new(cp).split_u(0.5);
        [l, r]
    }

    /// A flat unit square from `x0`, its plane tilted by `deg` about the edge x = x0.
    fn square(x0: f64, deg: f64, offset: DVec3) -> BezierPatch {
        let mut cp = [DVec3::ZERO; 16];
        let (s, c) = deg.to_radians().sin_cos();
        for j in 0..4 {
            for i in 0..4 {
                let (x, y) = (i as f64 / 3.0, j as f64 / 3.0);
                cp[4 * j + i] = offset + DVec3::new(x0 + x * c, y, x * s);
            }
        }
        BezierPatch::new(cp)
    }

    /// A bilinear patch (as a bicubic) over the quad `a b c d` (`a` at u = v = 0, `b` at
    /// u = 1, `d` at v = 1).
    fn quad(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> BezierPatch {
        let mut cp = [DVec3::ZERO; 16];
        for j in 0..4 {
            for i in 0..4 {
                let (x, y) = (i as f64 / 3.0, j as f64 / 3.0);
                cp[4 * j + i] = a.lerp(b, x).lerp(d.lerp(c, x), y);
            }
        }
        BezierPatch::new(cp)
    }

    fn report_of(g: Geometry) -> Report {
        let ts = TraceScene::build(&g, &GeometrySettings::default());
        check(&g, &ts.trims, 0.05)
    }

    fn geometry(patches: Vec<BezierPatch>) -> Geometry {
        Geometry {
            patches: patches.into_iter().map(|p| ScenePatch { patch: p.into(), material: 0 }).collect(),
            ..Default::default()
        }
    }

    fn report(patches: Vec<BezierPatch>) -> Report {
        report_of(geometry(patches))
    }

    fn pairs(r: &Report) -> Vec<(EdgeId, EdgeId)> {
        let mut v: Vec<_> = r.edges.iter().map(|e| (e.a.min(e.b), e.a.max(e.b))).collect();
        v.sort();
        v
    }

    #[test]
    fn collapsed_edges_and_slivers_pair_with_nothing() {
        // Near the search radius (0.05), a patch edge 0.01 long lies on every edge passing it,
        // and a strip 0.001 wide has both long edges on each other and on its neighbours':
        // pairing them all gave seven "shared" edges here (each sliver edge with every other
        // and with both neighbours, the short edge with the one it touches), where there is
        // one seam, between the squares either side of the strip, 0.001 apart.
        let v = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let wedge = quad(v(0.5, 1.0), v(0.51, 1.0), v(1.0, 2.0), v(0.0, 2.0)); // its v = 0 edge is 0.01 long
        let a = quad(v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0));
        let strip = quad(v(1.0, 0.0), v(1.001, 0.0), v(1.001, 1.0), v(1.0, 1.0));
        let b = quad(v(1.001, 0.0), v(2.0, 0.0), v(2.0, 1.0), v(1.001, 1.0));
        let r = report(vec![wedge, a, strip, b]);
        let e = |patch, side| EdgeId { patch, side };
        assert_eq!(pairs(&r), vec![(e(1, 1), e(3, 0))], "{:?}", r.edges);
        assert!((r.edges[0].g0 - 0.001).abs() < 1e-12 && r.edges[0].g1 < 1e-9, "{:?}", r.edges[0]);
        // The wedge's short edge and the strip's two ends; the strip's two long edges.
        assert_eq!((r.collapsed, r.slivers), (3, 2));
        assert_eq!(r.edges_considered, 16 - 5);
    }

    #[test]
    fn an_edge_whose_trim_keeps_the_other_side_is_no_seam() {
        // One flat surface of two patches, s in [0, 1] and [1, 2], trimmed to s <= 1: its
        // patch edge at s = 1 is the trim curve, the face's boundary. A square leaves that
        // boundary at 4 degrees, lying over the trimmed-away patch: the seam is the kept
        // patch's edge with the square's; the cut-away patch's edge, which lies on both, is
        // none.
        let v = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let kept = quad(v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0));
        let cut = quad(v(1.0, 0.0), v(2.0, 0.0), v(2.0, 1.0), v(1.0, 1.0));
        let mut g = geometry(vec![kept, cut, square(1.0, 4.0, DVec3::ZERO)]);
        g.trim_surfaces =
            vec![TrimSurface { loops: vec![TrimLoop::rect(DVec2::new(-1.0, -1.0), DVec2::new(1.0, 2.0))] }];
        g.patch_trims = (0..2)
            .map(|k| PatchTrim {
                patch: k,
                surface: 0,
                s: [k as f64, k as f64 + 1.0],
                t: [0.0, 1.0],
                angular: [false; 2],
            })
            .collect();
        let r = report_of(g);
        let e = |patch, side| EdgeId { patch, side };
        assert_eq!(pairs(&r), vec![(e(0, 1), e(2, 0))], "{:?}", r.edges);
        assert!((r.edges[0].g1 - 4.0).abs() < 1e-6, "{:?}", r.edges[0]);
    }

    #[test]
    fn a_fold_reads_as_the_angle_the_surface_turns_through() {
        // A square folded back over its neighbour by 170 degrees (a knife edge): the
        // patches' normals differ by 10 degrees up to orientation, but the surface turns
        // through 170.
        let r = report(vec![square(0.0, 0.0, DVec3::ZERO), square(1.0, 170.0, DVec3::ZERO)]);
        assert_eq!(r.edges.len(), 1, "{:?}", r.edges);
        assert!((r.edges[0].g1 - 170.0).abs() < 1e-6, "{:?}", r.edges[0]);
    }

    #[test]
    fn a_partial_overlap_is_found_from_either_end() {
        // One long edge against two short ones (a T-junction of patch rows), the long one
        // first: each short edge lies on it, not it on them.
        let v = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let long = quad(v(0.0, 0.0), v(1.0, 0.0), v(1.0, 2.0), v(0.0, 2.0));
        let low = quad(v(1.0, 0.0), v(2.0, 0.0), v(2.0, 1.0), v(1.0, 1.0));
        let high = quad(v(1.0, 1.0), v(2.0, 1.0), v(2.0, 2.0), v(1.0, 2.0));
        let r = report(vec![long, low, high]);
        let e = |patch, side| EdgeId { patch, side };
        assert_eq!(pairs(&r), vec![(e(0, 1), e(1, 0)), (e(0, 1), e(2, 0)), (e(1, 3), e(2, 2))], "{:?}", r.edges);
        let low = r.edges.iter().find(|x| x.a.patch.max(x.b.patch) == 1).expect("the low pair");
        assert_eq!(low.a, e(1, 0), "measured from the short edge");
        assert_eq!(low.span, (0.0, 1.0));
    }

    #[test]
    fn a_planted_gap_and_kink_are_found_and_a_g2_join_passes() {
        let tol = Tolerances { g0: 1e-4, g1: 0.1, g2: Some(1e-3) };
        // Three separate pairs: a G2 join, a 4 degree kink, a 0.003 gap.
        let [a, b] = g2_pair(DVec3::ZERO);
        let kink = [square(0.0, 0.0, DVec3::new(10.0, 0.0, 0.0)), square(1.0, 4.0, DVec3::new(10.0, 0.0, 0.0))];
        let mut gap = [square(0.0, 0.0, DVec3::new(20.0, 0.0, 0.0)), square(1.0, 0.0, DVec3::new(20.0, 0.0, 0.0))];
        for c in &mut gap[1].cp {
            c.z += 0.003;
        }
        let mut r = report(vec![a, b, kink[0], kink[1], gap[0], gap[1]]);
        assert_eq!(r.edges.len(), 3, "one shared edge per pair: {:?}", r.edges);
        r.sort_worst_first(&tol);
        let pair = |e: &SharedEdge| (e.a.patch.min(e.b.patch), e.a.patch.max(e.b.patch));
        let find = |p: (u32, u32)| *r.edges.iter().find(|e| pair(e) == p).expect("the pair");
        let (smooth, kinked, gapped) = (find((0, 1)), find((2, 3)), find((4, 5)));
        assert_eq!(smooth.fails(&tol), [false; 3], "{smooth:?}");
        assert!(smooth.g0 < 1e-12 && smooth.g1 < 1e-6 && smooth.g2 < 1e-6, "{smooth:?}");
        assert_eq!(kinked.fails(&tol), [false, true, false], "{kinked:?}");
        assert!((kinked.g1 - 4.0).abs() < 1e-6, "the kink's angle: {}", kinked.g1);
        assert_eq!(gapped.fails(&tol), [true, false, false], "{gapped:?}");
        assert!((gapped.g0 - 0.003).abs() < 1e-9, "the gap: {}", gapped.g0);
        assert_eq!(r.failing(&tol), 2);
        assert_eq!(pair(&r.edges[2]), (0, 1), "the smooth join sorts last");
    }

    #[test]
    fn a_curvature_jump_shows_as_g2_not_g1() {
        // A flat square met by a cylinder of radius 2 tangentially: G1, not G2.
        let flat = square(0.0, 0.0, DVec3::ZERO);
        let (r, a) = (2.0, 0.5f64);
        // The arc from angle 0 to a, as a cubic approximating (x, z) = (1 + r sin t, r (1 - cos t)):
        // exact tangent (x') and curvature at t = 0 by construction of a Hermite cubic.
        let p0 = DVec3::new(1.0, 0.0, 0.0);
        let p3 = DVec3::new(1.0 + r * a.sin(), 0.0, r * (1.0 - a.cos()));
        let h = 4.0 / 3.0 * (a / 4.0).tan() * r;
        let p1 = p0 + DVec3::X * h;
        let p2 = p3 - DVec3::new(a.cos(), 0.0, a.sin()) * h;
        let mut cp = [DVec3::ZERO; 16];
        for j in 0..4 {
            for (i, q) in [p0, p1, p2, p3].into_iter().enumerate() {
                cp[4 * j + i] = q + DVec3::Y * (j as f64 / 3.0);
            }
        }
        let rep = report(vec![flat, BezierPatch::new(cp)]);
        assert_eq!(rep.edges.len(), 1);
        let e = rep.edges[0];
        assert!(e.g0 < 1e-12 && e.g1 < 1e-9, "{e:?}");
        // The arc's curvature at its start: 1 / r within the cubic's approximation.
        assert!((e.g2 - 1.0 / r).abs() < 0.02, "G2 jump {} against {}", e.g2, 1.0 / r);
    }
}
