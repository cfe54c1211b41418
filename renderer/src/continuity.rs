//! The continuity check across patch edges (issue 21, item 2): every pair of patch edges
//! that lie on each other is sampled, and at each sample the position gap (G0), the angle
//! between the normals (G1) and the difference of the normal curvatures across the edge (G2)
//! are measured from the exact derivatives ([`crate::geometry::jet`]).
//!
//! Edges are the patches' own boundaries: the knot lines inside a NURBS surface (which
//! show its internal continuity) and the seams between surfaces whose boundaries are patch
//! edges (Bézier patch models, untrimmed NURBS). A trimmed face's boundary is its trim curve;
//! only the stretches of patch edges its trim keeps are sampled.

use std::collections::HashMap;

use glam::DVec3;

use crate::analysis::normal_curvature;
use crate::geometry::patch::Patch;
use crate::scene::Geometry;
use crate::trim::TrimState;
use crate::trim::prepared::PreparedTrims;

/// Samples along each edge.
const SAMPLES: usize = 12;

/// One of a patch's four edges: `u = 0`, `u = 1`, `v = 0`, `v = 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EdgeId {
    pub patch: u32,
    pub side: u8,
}

impl EdgeId {
    /// The edge's `(u, v)` at parameter `t` along it.
    pub fn uv(self, t: f64) -> (f64, f64) {
        match self.side {
            0 => (0.0, t),
            1 => (1.0, t),
            2 => (t, 0.0),
            _ => (t, 1.0),
        }
    }

    pub fn name(self) -> &'static str {
        ["u=0", "u=1", "v=0", "v=1"][self.side as usize & 3]
    }
}

/// Two edges that lie on each other, with their worst measures over the samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SharedEdge {
    pub a: EdgeId,
    pub b: EdgeId,
    /// The largest gap, normal angle (degrees) and curvature difference (1 / length).
    pub g0: f64,
    pub g1: f64,
    pub g2: f64,
    /// Where the worst G1 (else G0) sample lies, and the samples measured.
    pub at: DVec3,
    pub samples: usize,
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
}

/// The report: every shared edge found, worst first (by how far past its tolerance).
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    pub edges: Vec<SharedEdge>,
    /// Edges considered (of patches with area) and the search radius for "lying on".
    pub edges_considered: usize,
    pub near: f64,
}

impl Report {
    /// Sorted by the largest ratio of a measure to its tolerance.
    pub fn sort_worst_first(&mut self, tol: &Tolerances) {
        let score = |e: &SharedEdge| {
            let g2 = tol.g2.map_or(0.0, |t| e.g2 / t.max(1e-300));
            (e.g0 / tol.g0.max(1e-300)).max(e.g1 / tol.g1.max(1e-300)).max(g2)
        };
        self.edges.sort_by(|x, y| score(y).total_cmp(&score(x)));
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

fn kept(trims: &PreparedTrims, patch: u32, (u, v): (f64, f64)) -> bool {
    trims.state(patch as usize, u, v) != TrimState::Trimmed
}

/// Checks every pair of patch edges of `geometry` that lie within `near` of each other
/// (model units; a larger gap is an opening, not a seam) over their length.
pub fn check(geometry: &Geometry, trims: &PreparedTrims, near: f64) -> Report {
    let patches: Vec<&Patch> = geometry.patches.iter().map(|p| &p.patch).collect();
    let mut edges = Vec::new();
    for (k, p) in patches.iter().enumerate() {
        for side in 0..4u8 {
            let id = EdgeId { patch: k as u32, side };
            let points: Vec<DVec3> = (0..=SAMPLES)
                .map(|i| {
                    let (u, v) = id.uv(i as f64 / SAMPLES as f64);
                    p.eval(u, v)
                })
                .collect();
            let length: f64 = points.windows(2).map(|w| (w[1] - w[0]).length()).sum();
            if !(length > near * 1e-3) || !length.is_finite() {
                continue; // a collapsed edge (a pole)
            }
            let (lo, hi) =
                points.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), q| (a.min(*q), b.max(*q)));
            edges.push(EdgeSamples { id, points, lo: lo - near, hi: hi + near });
        }
    }
    // A hash grid over the edges' boxes, cells the median edge box's size.
    let mut sizes: Vec<f64> = edges.iter().map(|e| (e.hi - e.lo).max_element()).collect();
    sizes.sort_by(f64::total_cmp);
    let cell = sizes.get(sizes.len() / 2).copied().unwrap_or(1.0).max(1e-300);
    let key = |p: DVec3| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64, (p.z / cell).floor() as i64);
    let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    for (i, e) in edges.iter().enumerate() {
        let (a, b) = (key(e.lo), key(e.hi));
        if (b.0 - a.0 + 1) * (b.1 - a.1 + 1) * (b.2 - a.2 + 1) > 4096 {
            continue;
        }
        for x in a.0..=b.0 {
            for y in a.1..=b.1 {
                for z in a.2..=b.2 {
                    grid.entry((x, y, z)).or_default().push(i as u32);
                }
            }
        }
    }
    let mut out = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (i, ea) in edges.iter().enumerate() {
        let (a, b) = (key(ea.lo), key(ea.hi));
        let mut candidates = Vec::new();
        for x in a.0..=b.0 {
            for y in a.1..=b.1 {
                for z in a.2..=b.2 {
                    candidates.extend(grid.get(&(x, y, z)).into_iter().flatten().copied());
                }
            }
        }
        candidates.sort_unstable();
        candidates.dedup();
        for j in candidates {
            let eb = &edges[j as usize];
            if j as usize == i || !seen.insert((i.min(j as usize), i.max(j as usize))) {
                continue;
            }
            let overlap = ea.lo.cmple(eb.hi).all() && eb.lo.cmple(ea.hi).all();
            if !overlap {
                continue;
            }
            if let Some(s) = measure(&patches, trims, ea, eb, near) {
                out.push(s);
            }
        }
    }
    Report { edges: out, edges_considered: edges.len(), near }
}

/// The measures of edge `b` against `a`, if they lie on each other: every sample of `a`'s
/// interior within `near` of `b`, most of them inside `b`'s span.
fn measure(
    patches: &[&Patch],
    trims: &PreparedTrims,
    a: &EdgeSamples,
    b: &EdgeSamples,
    near: f64,
) -> Option<SharedEdge> {
    let (pa, pb) = (patches[a.id.patch as usize], patches[b.id.patch as usize]);
    let mut r = SharedEdge { a: a.id, b: b.id, g0: 0.0, g1: 0.0, g2: 0.0, at: a.points[SAMPLES / 2], samples: 0 };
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
        if !kept(trims, a.id.patch, uva) || !kept(trims, b.id.patch, uvb) {
            continue;
        }
        let (ja, jb) = (pa.eval_jet(uva.0, uva.1), pb.eval_jet(uvb.0, uvb.1));
        let (Some(na), Some(nb)) = (pa.normal(uva.0, uva.1), pb.normal(uvb.0, uvb.1)) else { continue };
        // Normals made to agree in orientation (patches of a model need not).
        let nb = if na.dot(nb) < 0.0 { -nb } else { nb };
        let g1 = na.cross(nb).length().atan2(na.dot(nb)).to_degrees(); // no acos cancellation near 0
        // The normal curvature across the edge, on each side.
        let tangent = if a.id.side < 2 { ja.dv } else { ja.du };
        let across = |n: DVec3| n.cross(tangent).normalize_or_zero();
        let g2 = match (normal_curvature(&ja, na, across(na)), normal_curvature(&jb, nb, across(nb))) {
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
    }
    (inside * 2 >= SAMPLES - 1 && r.samples > 0).then_some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bezier_patch::BezierPatch;
    use crate::scene::ScenePatch;
    use crate::trace_scene::{GeometrySettings, TraceScene};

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

    fn report(patches: Vec<BezierPatch>) -> Report {
        let g = Geometry {
            patches: patches.into_iter().map(|p| ScenePatch { patch: p.into(), material: 0 }).collect(),
            ..Default::default()
        };
        let ts = TraceScene::build(&g, &GeometrySettings::default());
        check(&g, &ts.trims, 0.05)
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
