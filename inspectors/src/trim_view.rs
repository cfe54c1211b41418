//! The trimming-loop view: a trimmed surface's `(s, t)` parameter domain with its loops
//! (outer and inner, orientation arrows), the kept region filled by a constrained Delaunay
//! triangulation of the loops, the renderer's 2D acceleration grid, the picked hit with its
//! in/out result, and live classification of the point under the cursor.
//!
//! The triangulation is [`crate::trim_mesh::TrimMesh`].

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use glam::DVec2;
use renderer::scene::Scene;
use renderer::trace_scene::TraceScene;
use renderer::trim::TrimSurface;

use crate::Command;
use crate::patch::Pick;
use crate::trim_mesh::{DEFAULT_TOLERANCE, TrimMesh};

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
