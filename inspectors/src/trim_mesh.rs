//! A trimmed surface's loops and the triangulation of its kept region ([`TrimMesh`], shown by
//! [`crate::trim_view`]): every loop's Bézier segments are flattened adaptively to a
//! tolerance (subdivision until the control points lie within it of the chord, which bounds
//! the curve's distance from it: the convex hull property), the polylines' edges are inserted
//! as constraints into spade's constrained Delaunay triangulation (Chew 1989; edges crossing
//! another loop's edges, as touching or overlapping loops in real files do, are split at the
//! crossing), and a triangle is kept when its centroid is inside by the renderer's own exact
//! even-odd classification against the curves ([`TrimGrid::contains`]), so the view shows
//! what the renderer keeps.

use glam::{DVec2, DVec3};
use renderer::trim::grid::TrimGrid;
use renderer::trim::reference::winding;
use renderer::trim::repair::repair;
use renderer::trim::{TrimSegment, TrimSurface, de_casteljau, eval_cubic, split_homogeneous};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// Flattening tolerance relative to the trim's bounding-box diagonal.
pub const DEFAULT_TOLERANCE: f64 = 2e-4;

/// One loop, flattened.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopView {
    /// The closed polyline (the first point is not repeated at the end).
    pub points: Vec<DVec2>,
    /// How many other loops enclose it: even for an outer boundary, odd for a hole.
    pub depth: usize,
    /// Signed area of the polyline: positive when counter-clockwise.
    pub signed_area: f64,
    /// Signed area enclosed by the exact curves (Green's theorem).
    pub exact_area: f64,
    pub segments: usize,
}

impl LoopView {
    pub fn is_outer(&self) -> bool {
        self.depth.is_multiple_of(2)
    }

    pub fn is_ccw(&self) -> bool {
        self.signed_area > 0.0
    }
}

/// A trimmed surface's loops and the triangulation of its kept region.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrimMesh {
    pub loops: Vec<LoopView>,
    /// The kept triangles (empty from [`TrimMesh::loops_only`]).
    pub triangles: Vec<[DVec2; 3]>,
    /// Triangles of the whole triangulation (kept or not).
    pub all_triangles: usize,
    /// The loops' bounding box.
    pub lo: DVec2,
    pub hi: DVec2,
    /// Absolute flattening tolerance used.
    pub tolerance: f64,
    /// Constraint edges split where they crossed other edges, and edges that could not be
    /// inserted at all.
    pub split_edges: usize,
    pub dropped_edges: usize,
    /// Repairs of the loops and triangulation problems.
    pub warnings: Vec<String>,
}

/// Appends the flattened cubic `c` (its start excluded) to `out`.
fn flatten(c: &[DVec2; 4], tol: f64, depth: u32, out: &mut Vec<DVec2>) {
    let chord = c[3] - c[0];
    let len = chord.length();
    let dist = |p: DVec2| {
        if len > 0.0 { (chord.perp_dot(p - c[0]) / len).abs() } else { (p - c[0]).length() }
    };
    if depth == 0 || dist(c[1]).max(dist(c[2])) <= tol {
        out.push(c[3]);
        return;
    }
    let m = |a: DVec2, b: DVec2| (a + b) * 0.5;
    let (p01, p12, p23) = (m(c[0], c[1]), m(c[1], c[2]), m(c[2], c[3]));
    let (p012, p123) = (m(p01, p12), m(p12, p23));
    let mid = m(p012, p123);
    flatten(&[c[0], p01, p012, mid], tol, depth - 1, out);
    flatten(&[mid, p123, p23, c[3]], tol, depth - 1, out);
}

/// [`flatten`] for a rational (or higher-degree) segment's homogeneous control points.
fn flatten_rational(h: &[DVec3], tol: f64, depth: u32, out: &mut Vec<DVec2>) {
    let q: Vec<DVec2> = h.iter().map(|h| h.truncate() / h.z).collect();
    let (a, b) = (q[0], q[q.len() - 1]);
    let (chord, len) = (b - a, (b - a).length());
    let dist = |p: DVec2| if len > 0.0 { (chord.perp_dot(p - a) / len).abs() } else { (p - a).length() };
    if depth == 0 || q.iter().all(|p| dist(*p) <= tol) {
        out.push(b);
        return;
    }
    let (l, r) = split_homogeneous(h, 0.5);
    flatten_rational(&l, tol, depth - 1, out);
    flatten_rational(&r, tol, depth - 1, out);
}

/// A segment's enclosed-area contribution `1/2 integral (x dy - y dx)`: exact for cubics
/// ([`green_area`]); for rational segments 5-point Gauss-Legendre on 16 intervals (the
/// integrand is smooth: error far below the flattening's).
pub fn segment_area(s: &TrimSegment) -> f64 {
    if let Some(c) = s.to_cubic() {
        return green_area(&c);
    }
    let h = s.homogeneous();
    let x = [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
    let w = [
        0.236_926_885_056_189,
        0.478_628_670_499_366,
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
    ];
    let n = 16;
    let mut sum = 0.0;
    for k in 0..n {
        for (xi, wi) in x.iter().zip(w) {
            let t = (k as f64 + 0.5 + 0.5 * xi) / n as f64;
            let (q, d) = de_casteljau(&h, t);
            let p = q.truncate() / q.z;
            let dp = (d.truncate() - p * d.z) / q.z;
            sum += 0.5 * wi / n as f64 * 0.5 * p.perp_dot(dp);
        }
    }
    sum
}

fn signed_area(p: &[DVec2]) -> f64 {
    let n = p.len();
    0.5 * (0..n).map(|i| p[i].perp_dot(p[(i + 1) % n])).sum::<f64>()
}

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// The domain mapped into `[-1, 1]^2` for spade, which rejects coordinates below `2^-142`
/// in magnitude (real files have `-4.6e-46` where they mean 0): relative precision is kept
/// and values far below it snap to 0.
#[derive(Clone, Copy, Debug)]
struct Local {
    center: DVec2,
    scale: f64,
}

impl Local {
    fn spade_point(self, p: DVec2) -> Point2<f64> {
        let q = (p - self.center) / self.scale;
        let snap = |x: f64| if x.abs() < 1e-30 { 0.0 } else { x };
        Point2::new(snap(q.x), snap(q.y))
    }

    fn point(self, p: Point2<f64>) -> DVec2 {
        self.center + DVec2::new(p.x, p.y) * self.scale
    }
}

/// Inserts the loops as constraints; `split`: split edges at crossings (otherwise skip them).
/// Returns (split, dropped) edge counts.
fn insert_loops(cdt: &mut Cdt, loops: &[LoopView], local: Local, split: bool) -> (usize, usize) {
    let (mut split_edges, mut dropped) = (0, 0);
    for l in loops {
        let handles: Vec<_> = l.points.iter().filter_map(|p| cdt.insert(local.spade_point(*p)).ok()).collect();
        dropped += l.points.len() - handles.len();
        let n = handles.len();
        for i in 0..n {
            let (a, b) = (handles[i], handles[(i + 1) % n]);
            if a == b {
                continue;
            }
            if cdt.can_add_constraint(a, b) {
                cdt.add_constraint(a, b);
            } else if split {
                cdt.add_constraint_and_split(a, b, |p| p);
                split_edges += 1;
            } else if cdt.try_add_constraint(a, b).is_empty() {
                dropped += 1;
            }
        }
    }
    (split_edges, dropped)
}

impl TrimMesh {
    /// The loops of `surface` (repaired as the renderer repairs them) flattened to `tolerance`
    /// times their bounding-box diagonal, and the triangles of their constrained Delaunay
    /// triangulation that `grid` (the renderer's classifier for this surface) keeps.
    pub fn build(surface: &TrimSurface, grid: &TrimGrid, tolerance: f64) -> TrimMesh {
        let mut mesh = Self::loops_only(surface, tolerance);
        if mesh.loops.is_empty() {
            return mesh;
        }
        let (lo, hi) = (mesh.lo, mesh.hi);
        let local = Local { center: (lo + hi) * 0.5, scale: ((hi - lo).max_element() * 0.5).max(f64::MIN_POSITIVE) };
        let mut warnings = std::mem::take(&mut mesh.warnings);
        let loops = std::mem::take(&mut mesh.loops);
        // spade may panic on near-degenerate input when splitting crossings; fall back to
        // skipping crossing edges, and report either way rather than fail.
        let build = |split: bool| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let mut cdt = Cdt::new();
                let counts = insert_loops(&mut cdt, &loops, local, split);
                (cdt, counts)
            }))
        };
        let result = match build(true) {
            Ok(r) => Some(r),
            Err(_) => {
                warnings.push("the triangulation failed while splitting crossing loops; crossing edges skipped".into());
                build(false).ok()
            }
        };
        match result {
            Some((cdt, (split, dropped))) => {
                mesh.split_edges = split;
                mesh.dropped_edges = dropped;
                if split > 0 {
                    warnings.push(format!("{split} loop edge(s) cross other loop edges: split at the crossings"));
                }
                if dropped > 0 {
                    warnings.push(format!("{dropped} loop edge(s) or point(s) could not be triangulated"));
                }
                for f in cdt.inner_faces() {
                    let [a, b, c] = f.positions().map(|p| local.point(p));
                    mesh.all_triangles += 1;
                    if grid.contains((a + b + c) / 3.0) {
                        mesh.triangles.push([a, b, c]);
                    }
                }
            }
            None => warnings.push("the triangulation failed: no fill shown".into()),
        }
        mesh.loops = loops;
        mesh.warnings = warnings;
        mesh
    }

    /// The loops alone, repaired, flattened and nested, with no triangulation.
    pub fn loops_only(surface: &TrimSurface, tolerance: f64) -> TrimMesh {
        let (fixed, warnings) = repair(surface);
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for p in fixed.loops.iter().flat_map(|l| &l.segments).flat_map(|s| s.points()) {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if fixed.loops.is_empty() {
            return TrimMesh { lo: DVec2::ZERO, hi: DVec2::ONE, warnings, ..Default::default() };
        }
        let tol = (tolerance.max(1e-9) * (hi - lo).length()).max(f64::MIN_POSITIVE);
        let mut loops: Vec<LoopView> = fixed
            .loops
            .iter()
            .map(|l| {
                let mut pts = Vec::new();
                if let Some(first) = l.segments.first() {
                    pts.push(first.start());
                }
                for s in &l.segments {
                    match s.to_cubic() {
                        Some(c) => flatten(&c, tol, 16, &mut pts),
                        None => flatten_rational(&s.homogeneous(), tol, 16, &mut pts),
                    }
                }
                // Closed: drop the repeated start and any repeated points.
                pts.dedup();
                while pts.len() > 1 && pts.last() == pts.first() {
                    pts.pop();
                }
                let exact_area = l.segments.iter().map(segment_area).sum();
                LoopView {
                    signed_area: signed_area(&pts),
                    exact_area,
                    points: pts,
                    depth: 0,
                    segments: l.segments.len(),
                }
            })
            .filter(|l| l.points.len() >= 3)
            .collect();
        // Nesting: a point of each loop (the middle of its first edge, so that loops touching
        // at vertices rarely matter) against every other loop.
        let depths: Vec<usize> = loops
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let q = l.points[0].lerp(l.points[1], 0.5);
                loops.iter().enumerate().filter(|(j, o)| *j != i && winding(&o.points, q).0 != 0).count()
            })
            .collect();
        for (l, d) in loops.iter_mut().zip(depths) {
            l.depth = d;
        }
        TrimMesh { loops, lo, hi, tolerance: tol, warnings, ..Default::default() }
    }

    /// Where `st` lies among the loops: the loops enclosing it and the nearest one.
    pub fn locate(&self, st: DVec2) -> LoopHit {
        let mut hit = LoopHit::default();
        for (i, l) in self.loops.iter().enumerate() {
            let (w, d) = winding(&l.points, st);
            if w != 0 {
                hit.enclosing.push(i);
            }
            if hit.nearest.is_none_or(|n| d < n.1) {
                hit.nearest = Some((i, d));
            }
        }
        hit
    }

    /// The kept area from the exact curves: each loop's enclosed area, added for outer loops
    /// and subtracted for holes (exact for loops that do not cross each other).
    pub fn exact_area(&self) -> f64 {
        self.loops.iter().map(|l| if l.is_outer() { l.exact_area.abs() } else { -l.exact_area.abs() }).sum()
    }

    /// Area of the kept triangles.
    pub fn area(&self) -> f64 {
        self.triangles.iter().map(|[a, b, c]| 0.5 * (*b - *a).perp_dot(*c - *a).abs()).sum()
    }
}

/// A point's place among a surface's loops (indices into [`TrimMesh::loops`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoopHit {
    /// The loops winding around it: an odd count keeps it.
    pub enclosing: Vec<usize>,
    /// The nearest loop and the distance to it in `(s, t)` (to the flattened curve).
    pub nearest: Option<(usize, f64)>,
}

/// A cubic Bézier segment's exact enclosed-area contribution `1/2 integral (x dy - y dx)`
/// (Green's theorem; the integrand is a degree-5 polynomial, so 3-point Gauss-Legendre is
/// exact).
pub fn green_area(c: &[DVec2; 4]) -> f64 {
    let d = |t: f64| {
        let s = 1.0 - t;
        (c[1] - c[0]) * (3.0 * s * s) + (c[2] - c[1]) * (6.0 * s * t) + (c[3] - c[2]) * (3.0 * t * t)
    };
    let (x, w) = ((0.6f64).sqrt(), [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0]);
    [0.5 - 0.5 * x, 0.5, 0.5 + 0.5 * x]
        .iter()
        .zip(w)
        .map(|(&t, w)| 0.5 * w * 0.5 * eval_cubic(c, t).perp_dot(d(t)))
        .sum()
}
