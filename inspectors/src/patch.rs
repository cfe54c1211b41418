//! The patch inspector: everything known about the point under a click (which patch, where it
//! came from, how the ray found it, what the trim made of it), and an overlay that draws the
//! patch's control net and its sub-patch outlines over the viewport.

use egui::{Color32, Painter, Pos2, Rect, Stroke};
use glam::{DVec2, DVec3};
use renderer::camera::Camera;
use renderer::geometry::patch::Patch;
use renderer::scene::{PatchOrigin, Scene};
use renderer::trace_scene::{Hit, HitKind, TraceScene};
use renderer::trim::TrimState;

use crate::Command;
use crate::trim_mesh::{LoopHit, TrimMesh};

/// Flattening tolerance (relative to the trim's size) for locating a pick among its loops.
const PICK_TOLERANCE: f64 = 1e-6;

/// Points per sub-patch edge in the outline overlay.
const EDGE_SAMPLES: usize = 12;

/// What was clicked on a patch.
#[derive(Clone, Debug, PartialEq)]
pub struct PatchPick {
    pub patch: u32,
    /// The source surface (file, IGES entity and DE line, name, degree, conversion error).
    pub origin: Option<PatchOrigin>,
    pub u: f64,
    pub v: f64,
    /// Newton steps of the ray/patch solver, and whether its subdivision fallback ran.
    pub steps: u32,
    pub fallback: bool,
    pub trim: TrimState,
    /// The trim surface the patch belongs to and the hit in its `(s, t)` domain.
    pub surface: Option<u32>,
    pub st: Option<DVec2>,
    /// The hit among its surface's loops (enclosing loops, nearest loop; indices into the
    /// repaired loops, as the trimming-loop view numbers them), and each loop's nesting depth.
    pub loop_hit: Option<LoopHit>,
    pub loop_depths: Vec<usize>,
    /// The patch as the renderer traces it (its control net is drawn over the view).
    pub bezier: Patch,
    /// Principal, Gaussian and mean curvatures at the hit, signed for the patch's normal
    /// (positive: the surface bends away from it), from the exact second derivatives.
    pub curvature: Option<renderer::analysis::Curvatures>,
    /// The `(u0, u1, v0, v1)` of the patch's sub-patches that survived trim culling.
    pub subpatches: Vec<[f64; 4]>,
    /// The sub-patch outlines as polylines on the surface (model space), four per sub-patch.
    pub outlines: Vec<Vec<DVec3>>,
    /// The surface's trim loops mapped onto its patches (model space), one polyline per run
    /// of loop points that lies on some patch; the nearest loop first.
    pub loop_curves: Vec<Vec<DVec3>>,
}

/// What was clicked: a patch or a mesh triangle.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    Patch(Box<PatchPick>),
    Triangle { index: u32, b1: f64, b2: f64 },
}

/// One picked point of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Pick {
    pub t: f64,
    pub point: DVec3,
    pub normal: DVec3,
    pub material: u32,
    pub target: Target,
    /// The pick before this one, for measuring: the distance between the two and both
    /// points' coordinates, normals and `(u, v)` (set by the workbench; `None` at first).
    pub previous: Option<Box<Pick>>,
}

/// A sub-patch rectangle's boundary, sampled on the surface.
fn outline(p: &Patch, r: [f64; 4]) -> [Vec<DVec3>; 4] {
    let [u0, u1, v0, v1] = r;
    let lerp = |a: f64, b: f64, k: usize| a + (b - a) * k as f64 / EDGE_SAMPLES as f64;
    let edge = |f: &dyn Fn(usize) -> (f64, f64)| {
        (0..=EDGE_SAMPLES)
            .map(|k| {
                let (u, v) = f(k);
                p.eval(u, v)
            })
            .collect::<Vec<_>>()
    };
    [
        edge(&|k| (lerp(u0, u1, k), v0)),
        edge(&|k| (u1, lerp(v0, v1, k))),
        edge(&|k| (lerp(u1, u0, k), v1)),
        edge(&|k| (u0, lerp(v1, v0, k))),
    ]
}

/// The loops of trim surface `surface` mapped through its patches onto the model: the
/// flattened loop, resampled densely in `(s, t)`, is evaluated point by point on the patch whose
/// `(s, t)` rectangle holds it; runs of points on no patch break the polyline. Loop `first`
/// comes first.
fn loops_on_surface(
    trace: &TraceScene,
    scene: &Scene,
    surface: u32,
    loops: &TrimMesh,
    first: usize,
) -> Vec<Vec<DVec3>> {
    let rects: Vec<_> = scene.patch_trims.iter().filter(|p| p.surface == surface).collect();
    let eps = 1e-9 * (loops.hi - loops.lo).length();
    let on = |q: DVec2| {
        rects.iter().find_map(|r| {
            let DVec2 { x: u, y: v } = r.unmap(q);
            let inside = |x: f64, d: f64| x >= -eps / d.abs() && x <= 1.0 + eps / d.abs();
            (inside(u, r.s[1] - r.s[0]) && inside(v, r.t[1] - r.t[0]))
                .then(|| trace.patches.get(r.patch as usize).map(|p| p.eval(u.clamp(0.0, 1.0), v.clamp(0.0, 1.0))))
                .flatten()
        })
    };
    let order = std::iter::once(first).chain((0..loops.loops.len()).filter(|&i| i != first));
    let mut out = Vec::new();
    for i in order {
        let Some(l) = loops.loops.get(i) else { continue };
        let mut run = Vec::new();
        // The pick's polyline resampled at a spacing of `step` in (s, t), so that each short
        // chord follows the surface (a straight trim segment is a curve on the model; its two
        // end points alone cut across it).
        let step = 1e-3 * (loops.hi - loops.lo).length();
        let n = l.points.len();
        let ends = l.points.iter().zip(l.points.iter().cycle().skip(1)).take(n);
        let along = ends.flat_map(|(&a, &b)| {
            let k = ((b - a).length() / step).ceil().clamp(1.0, 4096.0) as usize;
            (0..k).map(move |i| a + (b - a) * (i as f64 / k as f64))
        });
        for q in along.chain(l.points.first().copied()) {
            match on(q) {
                Some(p) => run.push(p),
                None if run.len() >= 2 => out.push(std::mem::take(&mut run)),
                None => run.clear(),
            }
        }
        if run.len() >= 2 {
            out.push(run);
        }
    }
    out
}

impl Pick {
    /// Everything about `hit`, found in the prepared scene and its source `scene`.
    pub fn new(hit: &Hit, trace: &TraceScene, scene: &Scene) -> Pick {
        let s = trace.surface(hit);
        let target = match hit.kind {
            HitKind::Patch { patch, u, v, steps, fallback } => {
                let bezier = trace.patches[patch as usize].clone();
                let curvature =
                    bezier.normal(u, v).and_then(|n| renderer::analysis::curvatures(&bezier.eval_jet(u, v), n));
                let subpatches: Vec<[f64; 4]> = trace
                    .subpatches
                    .iter()
                    .filter(|sp| sp.patch == patch)
                    .map(|sp| [sp.u0 as f64, sp.u1 as f64, sp.v0 as f64, sp.v1 as f64])
                    .collect();
                let outlines = subpatches.iter().flat_map(|r| outline(&bezier, *r)).collect();
                let map = trace.trims.patch(patch as usize);
                let st = map.map(|m| m.st(u, v));
                let loops = map
                    .and_then(|m| scene.trim_surfaces.get(m.grid as usize))
                    .map(|s| TrimMesh::loops_only(s, PICK_TOLERANCE));
                let loop_hit = loops.as_ref().zip(st).map(|(l, st)| l.locate(st));
                let loop_curves = match (map, &loops) {
                    (Some(m), Some(l)) => {
                        let nearest = loop_hit.as_ref().and_then(|h| h.nearest).map_or(0, |n| n.0);
                        loops_on_surface(trace, scene, m.grid, l, nearest)
                    }
                    _ => Vec::new(),
                };
                let loop_depths = loops.map(|l| l.loops.iter().map(|l| l.depth).collect()).unwrap_or_default();
                Target::Patch(Box::new(PatchPick {
                    patch,
                    origin: scene.origin_of(patch).cloned(),
                    u,
                    v,
                    steps,
                    fallback,
                    trim: trace.trim_state(hit),
                    surface: map.map(|m| m.grid),
                    st,
                    loop_hit,
                    loop_depths,
                    bezier,
                    curvature,
                    subpatches,
                    outlines,
                    loop_curves,
                }))
            }
            HitKind::Triangle { index, b1, b2 } => Target::Triangle { index, b1, b2 },
        };
        Pick {
            t: hit.t,
            point: hit.point,
            normal: s.normal,
            material: scene.shading.material_index(s.material),
            target,
            previous: None,
        }
    }

    pub fn patch(&self) -> Option<&PatchPick> {
        match &self.target {
            Target::Patch(p) => Some(p),
            Target::Triangle { .. } => None,
        }
    }

    /// The inspector's rows: a label and its value.
    pub fn rows(&self) -> Vec<(&'static str, String)> {
        let v3 = |p: DVec3| format!("({:.6}, {:.6}, {:.6})", p.x, p.y, p.z);
        let mut r = Vec::new();
        match &self.target {
            Target::Patch(p) => {
                r.push(("Patch", p.patch.to_string()));
                match &p.origin {
                    Some(o) => {
                        // The file's name (the panel shows the whole path on hover).
                        let name = std::path::Path::new(&o.file).file_name().map(|n| n.to_string_lossy().into_owned());
                        r.push(("File", name.unwrap_or_else(|| "(built in)".into())));
                        match o.entity {
                            0 => {}
                            renderer::scene::STEP_ADVANCED_FACE => {
                                r.push(("Entity", format!("#{} ADVANCED_FACE", o.de_line)));
                            }
                            renderer::scene::STEP_FACE_SURFACE => {
                                r.push(("Entity", format!("#{} FACE_SURFACE", o.de_line)));
                            }
                            t => r.push(("Entity", format!("type {t} at DE line {}", o.de_line))),
                        }
                        r.push(("Name", if o.name.is_empty() { "(none)".into() } else { o.name.clone() }));
                        r.push((
                            "Degree",
                            format!("{} x {}{}", o.degree.0, o.degree.1, if o.rational { ", rational" } else { "" }),
                        ));
                        let count = o.patches.end - o.patches.start;
                        let split = if count > o.pieces { ", split to meet the tolerance" } else { "" };
                        r.push((
                            "Conversion",
                            format!("{}{split}", if o.approximated { "approximated" } else { "exact" }),
                        ));
                        r.push(("Pieces", format!("{} Bezier -> {count} patch(es)", o.pieces)));
                        r.push(("Measured error", format!("{:.3e}", o.max_error)));
                    }
                    None => r.push(("Source", "not recorded".into())),
                }
                let [m, n] = p.bezier.degree();
                let weights = p
                    .bezier
                    .control_net()
                    .iter()
                    .fold((f64::INFINITY, 0.0f64), |(lo, hi), c| (lo.min(c.w), hi.max(c.w)));
                r.push((
                    "Traced as",
                    if p.bezier.is_rational() {
                        format!("rational {m} x {n} (weights {:.6} to {:.6})", weights.0, weights.1)
                    } else {
                        format!(
                            "{} {m} x {n}",
                            if matches!(p.bezier, Patch::Bicubic(_)) { "bicubic" } else { "polynomial" }
                        )
                    },
                ));
                r.push(("Hit (u, v)", format!("({:.6}, {:.6})", p.u, p.v)));
                if let Some(c) = &p.curvature {
                    let radius =
                        |k: f64| if k.abs() > 1e-300 { format!("{:.6}", 1.0 / k.abs()) } else { "flat".into() };
                    r.push((
                        "Principal curvatures (radii)",
                        format!("{:.6e}, {:.6e} ({}, {})", c.min, c.max, radius(c.min), radius(c.max)),
                    ));
                    r.push(("Gaussian, mean", format!("{:.6e}, {:.6e}", c.gaussian, c.mean)));
                }
                r.push(("Newton steps", p.steps.to_string()));
                r.push(("Fallback", if p.fallback { "ran (subdivision)".into() } else { "no".into() }));
                r.push(("Trim", p.trim.label().into()));
                if let (Some(s), Some(st)) = (p.surface, p.st) {
                    r.push(("Trim surface", format!("{s} at (s, t) = ({:.6}, {:.6})", st.x, st.y)));
                }
                if let Some(h) = &p.loop_hit {
                    let kind = |i: usize| if p.loop_depths[i] % 2 == 0 { "outer" } else { "inner" };
                    let inside: Vec<String> = h.enclosing.iter().map(|&i| format!("{i} ({})", kind(i))).collect();
                    let inside = if inside.is_empty() { "none".to_string() } else { inside.join(", ") };
                    r.push(("Enclosing loops", format!("{inside} of {}", p.loop_depths.len())));
                    if let Some((i, d)) = h.nearest {
                        r.push(("Nearest loop", format!("{i} ({}) at {d:.3e}", kind(i))));
                    }
                }
                r.push(("Sub-patches", p.subpatches.len().to_string()));
            }
            Target::Triangle { index, b1, b2 } => {
                r.push(("Triangle", index.to_string()));
                r.push(("Barycentrics", format!("({b1:.6}, {b2:.6})")));
            }
        }
        r.push(("t", format!("{:.6}", self.t)));
        r.push(("Point", v3(self.point)));
        r.push(("Normal", v3(self.normal)));
        r.push(("Material", self.material.to_string()));
        if let Some(q) = &self.previous {
            // Measuring: from the previous pick to this one.
            let d = self.point - q.point;
            r.push(("Distance from the last pick", format!("{:.6} ({})", d.length(), v3(d))));
            r.push(("Last pick", v3(q.point)));
            r.push(("Last pick's normal", v3(q.normal)));
            if let Some(p) = q.patch() {
                r.push(("Last pick's patch (u, v)", format!("{} ({:.6}, {:.6})", p.patch, p.u, p.v)));
            }
            let angle = self.normal.cross(q.normal).length().atan2(self.normal.dot(q.normal)).to_degrees();
            r.push(("Angle between the normals", format!("{angle:.4} degrees")));
        }
        r
    }

    /// Draws the picked patch's control net and sub-patch outlines (as `style` asks) and the
    /// hit point over the viewport `rect`, seen by `camera`; the film is assumed to fill `rect`.
    pub fn draw_overlay(&self, painter: &Painter, rect: Rect, camera: &Camera, style: &Overlay) {
        let Some(proj) = Projector::new(camera, rect) else { return };
        if let Some(p) = self.patch() {
            if style.subpatches {
                let stroke = Stroke::new(1.0, style.outline_color);
                for line in &p.outlines {
                    proj.polyline(painter, line, stroke);
                }
            }
            if style.trim_loops {
                for (i, line) in p.loop_curves.iter().enumerate() {
                    let w = if i == 0 { 2.0 } else { 1.0 };
                    proj.polyline(painter, line, Stroke::new(w, style.loop_color));
                }
            }
            if style.control_net {
                let stroke = Stroke::new(1.0, style.net_color);
                let [m, n] = p.bezier.degree();
                let net: Vec<DVec3> = p.bezier.control_net().iter().map(|c| c.truncate()).collect();
                for j in 0..=n {
                    proj.polyline(painter, &net[(m + 1) * j..(m + 1) * (j + 1)], stroke);
                }
                for i in 0..=m {
                    let column: Vec<DVec3> = (0..=n).map(|j| net[i + (m + 1) * j]).collect();
                    proj.polyline(painter, &column, stroke);
                }
                for c in &net {
                    if let Some(q) = proj.project(*c) {
                        painter.circle_filled(q, 2.5, style.net_color);
                    }
                }
            }
        }
        if let Some(q) = proj.project(self.point) {
            painter.circle_stroke(q, 5.0, Stroke::new(2.0, style.hit_color));
        }
    }
}

/// What [`Pick::draw_overlay`] draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlay {
    pub control_net: bool,
    pub subpatches: bool,
    /// The trim loops of the patch's surface, drawn on the surface.
    pub trim_loops: bool,
    pub net_color: Color32,
    pub loop_color: Color32,
    pub outline_color: Color32,
    pub hit_color: Color32,
}

impl Default for Overlay {
    fn default() -> Self {
        Self {
            control_net: true,
            subpatches: true,
            trim_loops: true,
            net_color: Color32::from_rgb(255, 200, 40),
            loop_color: Color32::from_rgb(255, 120, 220),
            outline_color: Color32::from_rgb(60, 220, 255),
            hit_color: Color32::from_rgb(255, 60, 60),
        }
    }
}

/// The camera's projection onto a viewport rectangle: the inverse of `Camera::frame`'s rays.
#[derive(Clone, Copy, Debug)]
pub struct Projector {
    eye: DVec3,
    u: DVec3,
    v: DVec3,
    w: DVec3,
    h: f64,
    aspect: f64,
    rect: Rect,
    near: f64,
    /// Orthographic: the target's distance, at which the image is as tall as the pinhole's.
    parallel: Option<f64>,
}

impl Projector {
    /// `None` for a degenerate camera or an empty rectangle.
    pub fn new(camera: &Camera, rect: Rect) -> Option<Projector> {
        let w = (camera.eye - camera.target).normalize_or_zero();
        let u = camera.up.cross(w).normalize_or_zero();
        let h = (0.5 * camera.fov_y.to_radians()).tan();
        if w == DVec3::ZERO || u == DVec3::ZERO || !(h > 0.0 && h.is_finite()) || rect.width() <= 0.0 {
            return None;
        }
        let near = 1e-6 * (camera.eye - camera.target).length();
        let aspect = rect.width() as f64 / rect.height().max(1.0) as f64;
        let parallel = camera.orthographic.then(|| (camera.eye - camera.target).length());
        Some(Projector { eye: camera.eye, u, v: w.cross(u), w, h, aspect, rect, near, parallel })
    }

    /// Camera-space `(x, y, depth)`.
    fn view(&self, p: DVec3) -> DVec3 {
        let d = p - self.eye;
        DVec3::new(d.dot(self.u), d.dot(self.v), -d.dot(self.w))
    }

    fn screen(&self, c: DVec3) -> Pos2 {
        let depth = self.parallel.unwrap_or(c.z);
        let x = c.x / (depth * self.h * self.aspect);
        let y = c.y / (depth * self.h);
        let r = self.rect;
        Pos2::new(r.left() + ((x + 1.0) * 0.5) as f32 * r.width(), r.top() + ((1.0 - y) * 0.5) as f32 * r.height())
    }

    /// Where `p` appears in the viewport; `None` behind the camera.
    pub fn project(&self, p: DVec3) -> Option<Pos2> {
        let c = self.view(p);
        (c.z > self.near && c.is_finite()).then(|| self.screen(c))
    }

    /// Draws the 3D polyline `pts`, clipped at the near plane.
    pub fn polyline(&self, painter: &Painter, pts: &[DVec3], stroke: Stroke) {
        let mut run: Vec<Pos2> = Vec::with_capacity(pts.len());
        let flush = |run: &mut Vec<Pos2>| {
            if run.len() >= 2 {
                painter.add(egui::Shape::line(std::mem::take(run), stroke));
            }
            run.clear();
        };
        for w in pts.windows(2) {
            let (a0, b0) = (self.view(w[0]), self.view(w[1]));
            let (a_in, b_in) = (a0.z > self.near, b0.z > self.near);
            if !(a0.is_finite() && b0.is_finite()) || !(a_in || b_in) {
                flush(&mut run);
                continue;
            }
            let cut = |p: DVec3, q: DVec3| p + (q - p) * ((self.near - p.z) / (q.z - p.z));
            if !a_in {
                flush(&mut run);
            }
            if run.is_empty() {
                run.push(self.screen(if a_in { a0 } else { cut(a0, b0) }));
            }
            run.push(self.screen(if b_in { b0 } else { cut(b0, a0) }));
            if !b_in {
                flush(&mut run);
            }
        }
        flush(&mut run);
    }
}

/// The patch inspector panel: the pick's rows and the overlay switches.
#[derive(Clone, Debug)]
pub struct PatchInspector {
    pub show_control_net: bool,
    pub show_subpatches: bool,
    pub show_trim_loops: bool,
}

impl Default for PatchInspector {
    fn default() -> Self {
        Self { show_control_net: true, show_subpatches: true, show_trim_loops: true }
    }
}

impl PatchInspector {
    /// What the overlay should draw, from the panel's switches.
    pub fn overlay(&self) -> Overlay {
        Overlay {
            control_net: self.show_control_net,
            subpatches: self.show_subpatches,
            trim_loops: self.show_trim_loops,
            ..Overlay::default()
        }
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, pick: Option<&Pick>) -> Vec<Command> {
        let mut out = Vec::new();
        ui.heading("Patch inspector");
        let Some(pick) = pick else {
            ui.label("Click a surface in the viewport to inspect it.");
            return out;
        };
        egui::Grid::new("patch_inspector_rows").num_columns(2).striped(true).show(ui, |ui| {
            let path = pick.patch().and_then(|p| p.origin.as_ref()).map(|o| o.file.as_str()).unwrap_or_default();
            for (k, v) in pick.rows() {
                ui.label(k);
                let r = ui.label(v);
                if k == "File" && !path.is_empty() {
                    r.on_hover_text(path);
                }
                ui.end_row();
            }
        });
        ui.separator();
        if ui.checkbox(&mut self.show_control_net, "Control net").changed() {
            out.push(Command::ShowControlNet(self.show_control_net));
        }
        if ui.checkbox(&mut self.show_subpatches, "Sub-patch outlines").changed() {
            out.push(Command::ShowSubPatches(self.show_subpatches));
        }
        // Read by `overlay()` alone: no scene state depends on it.
        ui.checkbox(&mut self.show_trim_loops, "Trim loops on the surface");
        ui.horizontal(|ui| {
            if let Some(p) = pick.patch() {
                if let Some(s) = p.surface
                    && ui.button("Show trim loops").clicked()
                {
                    out.push(Command::SelectSurface(Some(s)));
                }
                if ui.button("Select patch").clicked() {
                    out.push(Command::SelectPatch(Some(p.patch)));
                }
            }
            if ui.button("Clear selection").clicked() {
                out.push(Command::SelectPatch(None));
            }
        });
        out
    }
}
