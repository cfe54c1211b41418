//! The trimming-loop view: a trimmed surface's `(s, t)` parameter domain with its loops
//! (outer and inner, orientation arrows), the kept region filled by a constrained Delaunay
//! triangulation of the loops, the renderer's 2D acceleration grid, the picked hit with its
//! in/out result, and live classification of the point under the cursor.
//!
//! The triangulation ([`TrimMesh`]): every loop's Bézier segments are flattened adaptively to a
//! tolerance (subdivision until the control points lie within it of the chord, which bounds
//! the curve's distance from it: the convex hull property), the polylines' edges are inserted
//! as constraints into spade's constrained Delaunay triangulation (Chew 1989; edges crossing
//! another loop's edges, as touching or overlapping loops in real files do, are split at the
//! crossing), and a triangle is kept when its centroid is inside by the renderer's own exact
//! even-odd classification against the curves ([`TrimGrid::contains`]), so the view shows
//! what the renderer keeps.

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use glam::{DVec2, DVec3};
use renderer::scene::Scene;
use renderer::trace_scene::TraceScene;
use renderer::trim::grid::TrimGrid;
use renderer::trim::reference::winding;
use renderer::trim::repair::repair;
use renderer::trim::{TrimSegment, TrimSurface, de_casteljau, eval_cubic, split_homogeneous};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::Command;
use crate::patch::Pick;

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

/// The point under the cursor, classified live.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hover {
    pub st: DVec2,
    pub inside: bool,
    /// The nearest loop and the distance to it.
    pub nearest_loop: Option<(usize, f64)>,
    /// The grid cell under it: `(i, j)`, pieces listed, whether its centre is inside.
    pub cell: Option<(u32, u32, usize, bool)>,
}

/// The trimming-loop view's state.
#[derive(Clone, Debug)]
pub struct TrimView {
    /// The surface shown (it follows each new pick).
    pub surface: Option<u32>,
    pub show_fill: bool,
    pub show_grid: bool,
    pub show_edges: bool,
    pub show_patches: bool,
    /// One scale for `s` and `t` (otherwise the domain is stretched to fill the canvas, as
    /// parameter domains are often long and thin).
    pub equal_axes: bool,
    /// Flattening tolerance relative to the trim's diagonal.
    pub tolerance: f64,
    /// The point under the cursor, if it is over the domain.
    pub hover: Option<Hover>,
    /// View: the `(s, t)` at the canvas centre and the zoom (1: the loops fill the canvas).
    center: Option<DVec2>,
    zoom: f64,
    last_pick: Option<(u32, u32)>,
    cache: Option<(u32, TrimSurface, f64, TrimMesh)>,
    /// The canvas rectangle of the last frame (for tests and tooltips).
    pub canvas: Option<Rect>,
}

impl Default for TrimView {
    fn default() -> Self {
        Self {
            surface: None,
            show_fill: true,
            show_grid: true,
            show_edges: false,
            show_patches: true,
            equal_axes: false,
            tolerance: DEFAULT_TOLERANCE,
            hover: None,
            center: None,
            zoom: 1.0,
            last_pick: None,
            cache: None,
            canvas: None,
        }
    }
}

/// `(s, t)` to screen: t grows upwards.
#[derive(Clone, Copy, Debug)]
struct View {
    rect: Rect,
    center: DVec2,
    /// Pixels per unit of `s` and of `t`.
    scale: DVec2,
}

impl View {
    fn screen(&self, p: DVec2) -> Pos2 {
        let d = (p - self.center) * self.scale;
        self.rect.center() + Vec2::new(d.x as f32, -d.y as f32)
    }

    fn domain(&self, q: Pos2) -> DVec2 {
        let d = q - self.rect.center();
        self.center + DVec2::new(d.x as f64, -d.y as f64) / self.scale
    }
}

const KEPT_FILL: Color32 = Color32::from_rgba_premultiplied(40, 110, 60, 255);
const OUTER: Color32 = Color32::from_rgb(90, 200, 255);
const INNER: Color32 = Color32::from_rgb(255, 150, 60);

impl TrimView {
    /// The mesh of the surface shown, if one is (built on first use and cached).
    pub fn mesh(&self) -> Option<&TrimMesh> {
        self.cache.as_ref().map(|c| &c.3)
    }

    /// The screen position of `(s, t)` in the last frame's canvas (for tests and the app).
    pub fn screen_of(&self, st: DVec2) -> Option<Pos2> {
        let v = self.view()?;
        Some(v.screen(st))
    }

    fn view(&self) -> Option<View> {
        let rect = self.canvas?;
        let m = self.mesh()?;
        let ext = (m.hi - m.lo).max(DVec2::splat(1e-300));
        let fit = DVec2::new(rect.width() as f64 / ext.x, rect.height() as f64 / ext.y) * 0.92;
        let fit = if self.equal_axes { DVec2::splat(fit.min_element()) } else { fit };
        Some(View { rect, center: self.center.unwrap_or((m.lo + m.hi) * 0.5), scale: fit * self.zoom })
    }

    fn refresh(&mut self, surface: u32, scene: &Scene, trace: &TraceScene) -> bool {
        let (Some(s), Some(g)) = (scene.trim_surfaces.get(surface as usize), trace.trims.grids.get(surface as usize))
        else {
            self.cache = None;
            return false;
        };
        let fresh = matches!(&self.cache, Some((k, c, tol, _)) if *k == surface && c == s && *tol == self.tolerance);
        if !fresh {
            let mesh = TrimMesh::build(s, g, self.tolerance);
            self.cache = Some((surface, s.clone(), self.tolerance, mesh));
            self.center = None;
            self.zoom = 1.0;
        }
        true
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, scene: &Scene, trace: &TraceScene, pick: Option<&Pick>) -> Vec<Command> {
        let mut out = Vec::new();
        ui.heading("Trimming loops");
        let picked = pick.and_then(|p| p.patch()).and_then(|p| Some((p.patch, p.surface?)));
        if picked.is_some() && picked != self.last_pick {
            self.surface = picked.map(|p| p.1);
        }
        self.last_pick = picked;
        let count = scene.trim_surfaces.len().min(trace.trims.grids.len());
        if count == 0 {
            ui.label("The scene has no trimmed surfaces.");
            return out;
        }
        ui.horizontal(|ui| {
            let mut k = self.surface.unwrap_or(0).min(count as u32 - 1);
            let label = ui.label("Surface");
            let r = ui.add(egui::DragValue::new(&mut k).range(0..=count as u32 - 1)).labelled_by(label.id);
            if r.changed() || self.surface.is_none() {
                if r.changed() {
                    out.push(Command::SelectSurface(Some(k)));
                }
                self.surface = Some(k);
            }
            ui.label(format!("of {count}"));
            if ui.button("Reset view").clicked() {
                self.center = None;
                self.zoom = 1.0;
            }
        });
        ui.horizontal_wrapped(|ui| {
            ui.checkbox(&mut self.show_fill, "Kept region");
            ui.checkbox(&mut self.show_edges, "Triangles");
            ui.checkbox(&mut self.show_grid, "Grid cells");
            ui.checkbox(&mut self.show_patches, "Patches");
            ui.checkbox(&mut self.equal_axes, "Equal axes");
        });
        let Some(surface) = self.surface else { return out };
        if !self.refresh(surface, scene, trace) {
            return out;
        }
        let grid = &trace.trims.grids[surface as usize];
        let (nx, ny) = grid.cells();
        if let Some(m) = self.mesh() {
            let outer = m.loops.iter().filter(|l| l.is_outer()).count();
            ui.label(format!(
                "{} loops ({} outer, {} inner), {} segments, {} monotone pieces; grid {nx} x {ny}; {} of {} triangles kept, area {:.6} (exact {:.6})",
                m.loops.len(),
                outer,
                m.loops.len() - outer,
                grid.segments,
                grid.pieces.len(),
                m.triangles.len(),
                m.all_triangles,
                m.area(),
                m.exact_area()
            ));
            for w in &m.warnings {
                ui.colored_label(Color32::YELLOW, w);
            }
        }
        if let Some((p, st)) =
            pick.and_then(|p| p.patch()).filter(|p| p.surface == Some(surface)).and_then(|p| Some((p, p.st?)))
        {
            ui.label(format!("Hit of patch {} at (s, t) = ({:.6}, {:.6}): {}", p.patch, st.x, st.y, p.trim.label()));
        }
        // Square-ish, as wide as the panel (inside a scroll area the height is unbounded).
        let w = ui.available_width().max(120.0);
        let size = Vec2::new(w, ui.available_height().clamp(200.0, w.max(200.0)));
        let (response, painter) = ui.allocate_painter(size, Sense::click_and_drag());
        self.canvas = Some(response.rect);
        let Some(view) = self.view() else { return out };
        // Zoom about the cursor, pan by dragging.
        if response.hovered() {
            // The wheel zooms the view, not an enclosing scroll area.
            let scroll = ui.input_mut(|i| std::mem::take(&mut i.smooth_scroll_delta).y);
            let zoom = ui.input(|i| i.zoom_delta()) as f64 * (scroll as f64 / 200.0).exp();
            if zoom != 1.0
                && let Some(q) = response.hover_pos()
            {
                let before = view.domain(q);
                self.zoom = (self.zoom * zoom).clamp(0.05, 1e7);
                let v2 = View { scale: view.scale * zoom, ..view };
                self.center = Some(view.center + (before - v2.domain(q)));
            }
        }
        if response.dragged() {
            let d = response.drag_delta();
            self.center = Some(view.center - DVec2::new(d.x as f64, -d.y as f64) / view.scale);
        }
        let Some(view) = self.view() else { return out };
        let painter = painter.with_clip_rect(response.rect);
        painter.rect_filled(response.rect, 0.0, Color32::from_gray(24));
        let Some((_, _, _, mesh)) = &self.cache else { return out };
        if self.show_fill || self.show_edges {
            let mut m = egui::Mesh::default();
            for tri in &mesh.triangles {
                let base = m.vertices.len() as u32;
                for p in tri {
                    m.colored_vertex(view.screen(*p), KEPT_FILL);
                }
                m.add_triangle(base, base + 1, base + 2);
            }
            if self.show_fill {
                painter.add(m);
            }
            if self.show_edges {
                let s = Stroke::new(0.5, Color32::from_gray(140));
                for [a, b, c] in &mesh.triangles {
                    let (a, b, c) = (view.screen(*a), view.screen(*b), view.screen(*c));
                    painter.add(egui::Shape::closed_line(vec![a, b, c], s));
                }
            }
        }
        if self.show_grid {
            let (origin, cell) = grid.cell_layout();
            let s = Stroke::new(0.5, Color32::from_rgba_unmultiplied(200, 200, 200, 60));
            // Only where the lines stay apart on screen: the visible cells, those listing
            // curve pieces tinted by how many.
            if (cell * view.scale).min_element() >= 4.0 {
                let (a, b) = (view.domain(response.rect.left_bottom()), view.domain(response.rect.right_top()));
                let clamp = |x: f64, n: u32| x.clamp(0.0, n as f64) as u32;
                let (i0, i1) =
                    (clamp(((a.x - origin.x) / cell.x).floor(), nx), clamp(((b.x - origin.x) / cell.x).ceil(), nx));
                let (j0, j1) =
                    (clamp(((a.y - origin.y) / cell.y).floor(), ny), clamp(((b.y - origin.y) / cell.y).ceil(), ny));
                let mut tint = egui::Mesh::default();
                for j in j0..j1 {
                    for i in i0..i1 {
                        if let Some((n, _)) = grid.cell_info(i, j).filter(|c| c.0 > 0) {
                            let lo = origin + cell * DVec2::new(i as f64, j as f64);
                            let r = Rect::from_two_pos(view.screen(lo), view.screen(lo + cell));
                            let alpha = (12 + 10 * n.min(8)) as u8;
                            tint.add_colored_rect(r, Color32::from_rgba_unmultiplied(255, 255, 120, alpha));
                        }
                    }
                }
                painter.add(tint);
                let (lo, hi) = (
                    origin + cell * DVec2::new(i0 as f64, j0 as f64),
                    origin + cell * DVec2::new(i1 as f64, j1 as f64),
                );
                for i in i0..=i1 {
                    let x = origin.x + cell.x * i as f64;
                    painter.line_segment([view.screen(DVec2::new(x, lo.y)), view.screen(DVec2::new(x, hi.y))], s);
                }
                for j in j0..=j1 {
                    let y = origin.y + cell.y * j as f64;
                    painter.line_segment([view.screen(DVec2::new(lo.x, y)), view.screen(DVec2::new(hi.x, y))], s);
                }
            } else {
                painter.text(
                    response.rect.left_top() + Vec2::new(6.0, 4.0),
                    egui::Align2::LEFT_TOP,
                    format!("grid {nx} x {ny}: zoom in to see its cells"),
                    egui::FontId::proportional(12.0),
                    Color32::GRAY,
                );
            }
        }
        if self.show_patches {
            for pt in scene.patch_trims.iter().filter(|p| p.surface == surface) {
                let sel = picked.map(|p| p.0) == Some(pt.patch);
                let (a, b) = (DVec2::new(pt.s[0], pt.t[0]), DVec2::new(pt.s[1], pt.t[1]));
                let r = Rect::from_two_pos(view.screen(a), view.screen(b));
                let c = if sel { Color32::WHITE } else { Color32::from_rgba_unmultiplied(160, 160, 255, 50) };
                painter.rect_stroke(r, 0.0, Stroke::new(if sel { 1.5 } else { 0.5 }, c), egui::StrokeKind::Middle);
            }
        }
        let picked_loop = pick
            .and_then(|p| p.patch())
            .filter(|p| p.surface == Some(surface))
            .and_then(|p| p.loop_hit.as_ref()?.nearest.map(|n| n.0));
        for (i, l) in mesh.loops.iter().enumerate() {
            let color = if l.is_outer() { OUTER } else { INNER };
            let pts: Vec<Pos2> = l.points.iter().map(|p| view.screen(*p)).collect();
            let width = if picked_loop == Some(i) { 3.0 } else { 1.5 };
            painter.add(egui::Shape::closed_line(pts.clone(), Stroke::new(width, color)));
            draw_arrows(&painter, &pts, color);
        }
        if let Some(p) = pick.and_then(|p| p.patch()).filter(|p| p.surface == Some(surface))
            && let Some(st) = p.st
        {
            let q = view.screen(st);
            let c = if grid.contains(st) { Color32::GREEN } else { Color32::RED };
            painter.circle_stroke(q, 6.0, Stroke::new(2.0, c));
            painter.line_segment([q - Vec2::X * 9.0, q + Vec2::X * 9.0], Stroke::new(1.0, c));
            painter.line_segment([q - Vec2::Y * 9.0, q + Vec2::Y * 9.0], Stroke::new(1.0, c));
        }
        // Live classification under the cursor.
        self.hover = response.hover_pos().map(|q| {
            let st = view.domain(q);
            let (origin, cell) = grid.cell_layout();
            let f = ((st - origin) / cell).floor();
            let cell = (f.x >= 0.0 && f.y >= 0.0)
                .then(|| grid.cell_info(f.x as u32, f.y as u32).map(|(n, c)| (f.x as u32, f.y as u32, n, c)))
                .flatten();
            let nearest_loop = self.mesh().and_then(|m| m.locate(st).nearest);
            Hover { st, inside: grid.contains(st), nearest_loop, cell }
        });
        if let (Some(h), Some(q)) = (self.hover, response.hover_pos()) {
            let text = format!(
                "({:.6}, {:.6}) {}{}{}",
                h.st.x,
                h.st.y,
                if h.inside { "in" } else { "out" },
                h.nearest_loop.map(|(i, d)| format!("\nnearest loop {i} at {d:.3e}")).unwrap_or_default(),
                h.cell.map(|(i, j, n, _)| format!("\ncell ({i}, {j}): {n} piece(s)")).unwrap_or_default()
            );
            let color = if h.inside { Color32::GREEN } else { Color32::from_rgb(255, 90, 90) };
            painter.circle_filled(q, 3.0, color);
            // Beside the cursor, on the side with room.
            let right = q.x > response.rect.right() - 220.0;
            let below = q.y < response.rect.top() + 60.0;
            let offset = Vec2::new(if right { -12.0 } else { 12.0 }, if below { 12.0 } else { -12.0 });
            let align = match (right, below) {
                (false, false) => egui::Align2::LEFT_BOTTOM,
                (true, false) => egui::Align2::RIGHT_BOTTOM,
                (false, true) => egui::Align2::LEFT_TOP,
                (true, true) => egui::Align2::RIGHT_TOP,
            };
            // On a dark backing, readable over the fill and the loops.
            let galley = painter.layout_no_wrap(text, egui::FontId::monospace(12.0), color);
            let r = align.anchor_size(q + offset, galley.size());
            painter.rect_filled(r.expand(3.0), 3.0, Color32::from_black_alpha(190));
            painter.galley(r.min, galley, color);
            if response.clicked()
                && let Some(pt) = scene.patch_trims.iter().find(|p| {
                    p.surface == surface
                        && (h.st.x - p.s[0]) * (h.st.x - p.s[1]) <= 0.0
                        && (h.st.y - p.t[0]) * (h.st.y - p.t[1]) <= 0.0
                })
            {
                out.push(Command::SelectPatch(Some(pt.patch)));
            }
        }
        out
    }
}

/// Arrowheads along the closed screen polyline `pts`, about every 80 pixels (at least 3),
/// pointing along the loop's direction.
fn draw_arrows(painter: &egui::Painter, pts: &[Pos2], color: Color32) {
    let n = pts.len();
    let len: f32 = (0..n).map(|i| (pts[(i + 1) % n] - pts[i]).length()).sum();
    if len < 12.0 {
        return;
    }
    let count = (len / 80.0).clamp(3.0, 64.0) as usize;
    let step = len / count as f32;
    let (mut next, mut acc) = (step * 0.5, 0.0);
    for i in 0..n {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        let d = (b - a).length();
        while d > 0.0 && next <= acc + d {
            let t = (next - acc) / d;
            let p = a + (b - a) * t;
            let dir = (b - a) / d;
            let side = Vec2::new(-dir.y, dir.x);
            let tip = p + dir * 5.0;
            painter.add(egui::Shape::convex_polygon(
                vec![tip, p - dir * 4.0 + side * 4.0, p - dir * 4.0 - side * 4.0],
                color,
                Stroke::NONE,
            ));
            next += step;
        }
        acc += d;
    }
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
