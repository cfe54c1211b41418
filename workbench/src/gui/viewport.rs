//! The viewport's camera controls and the film texture.
//!
//! Mouse: left drag orbits about the target, right or middle drag pans, the wheel zooms
//! (dollies towards the target); keys: W/S fly forward and back, A/D sideways, Q/E down and up
//! (0.4 of the distance to the target per second), F frames all, O switches between perspective
//! and orthographic, G and R switch the gizmo on the selected part to moving and turning
//! ([`super::gizmo`]). A click without a drag picks.

use std::time::{Duration, Instant};

use egui::{ColorImage, Key, PointerButton, Rect, Sense, TextureHandle, TextureOptions, Ui};
use glam::DVec3;
use renderer::camera::Camera;
use renderer::math::Aabb;
use renderer::pixel_aux::PixelAux;
use renderer::scene::ClipPlane;
use renderer::session::FilmView;
use renderer::tonemap::ToneMap;

use super::Workbench;
use super::command::AppCommand;
use super::gizmo::GizmoMode;

/// The input of one frame that moves the camera.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Pointer drag in points: orbit (left button) and pan (right or middle button).
    pub orbit: egui::Vec2,
    pub pan: egui::Vec2,
    /// Wheel, points.
    pub zoom: f32,
    /// Fly direction in camera space: x right, y up, z forward; each in -1..=1.
    pub fly: DVec3,
    /// Seconds this frame stands for (for flying).
    pub dt: f32,
}

impl Motion {
    pub fn is_still(&self) -> bool {
        self.orbit == egui::Vec2::ZERO && self.pan == egui::Vec2::ZERO && self.zoom == 0.0 && self.fly == DVec3::ZERO
    }

    /// The fly keys held this frame (none with Ctrl held: Ctrl+S saves, Ctrl+Q quits).
    pub fn fly_keys(i: &egui::InputState) -> DVec3 {
        if i.modifiers.command {
            return DVec3::ZERO;
        }
        let axis = |plus: Key, minus: Key| (i.key_down(plus) as i32 - i.key_down(minus) as i32) as f64;
        DVec3::new(axis(Key::D, Key::A), axis(Key::E, Key::Q), axis(Key::W, Key::S))
    }
}

/// Radians of orbit per point of drag.
const ORBIT_PER_POINT: f64 = 0.008;

/// Applies one frame's motion to `cam`; `size` is the scene's diagonal (the closest zoom), `height`
/// the viewport's height in points (for panning at the target's depth).
pub fn apply(cam: &Camera, m: &Motion, size: f64, height: f32) -> Camera {
    let mut c = *cam;
    let up = c.up.normalize_or(DVec3::Y);
    if m.orbit != egui::Vec2::ZERO {
        let off = c.eye - c.target;
        let r = off.length().max(1e-12);
        // Yaw about the up axis, pitch about the camera's right axis, kept off the poles.
        let yaw = -(m.orbit.x as f64) * ORBIT_PER_POINT;
        let pitch = -(m.orbit.y as f64) * ORBIT_PER_POINT;
        let dir = off / r;
        let elev = dir.dot(up).clamp(-1.0, 1.0).asin();
        let new_elev = (elev + pitch).clamp(-1.5, 1.5);
        let flat = (dir - up * dir.dot(up)).normalize_or(up.any_orthonormal_vector());
        let flat = glam::DQuat::from_axis_angle(up, yaw) * flat;
        c.eye = c.target + (flat * new_elev.cos() + up * new_elev.sin()) * r;
    }
    let forward = (c.target - c.eye).normalize_or(-DVec3::Z);
    let right = forward.cross(up).normalize_or(DVec3::X);
    let cam_up = right.cross(forward);
    if m.pan != egui::Vec2::ZERO {
        let dist = (c.target - c.eye).length();
        let per_point = 2.0 * dist * (0.5 * c.fov_y.to_radians()).tan() / height.max(1.0) as f64;
        let d = (-right * m.pan.x as f64 + cam_up * m.pan.y as f64) * per_point;
        c.eye += d;
        c.target += d;
    }
    if m.zoom != 0.0 {
        let dist = (c.target - c.eye).length();
        let new = (dist * (-(m.zoom as f64) * 0.002).exp()).max(size * 1e-4);
        c.eye = c.target - forward * new;
    }
    if m.fly != DVec3::ZERO {
        // 0.4 of the distance to the target per second: the same feel at any scale.
        let step = (c.target - c.eye).length() * 0.4 * m.dt as f64;
        let d = (right * m.fly.x + cam_up * m.fly.y + forward * m.fly.z) * step;
        c.eye += d;
        c.target += d;
    }
    c
}

/// The curvature scale over the viewport: the colour bar of the analysis's map
/// ([`renderer::analysis::ramp`] over its resolved range) along the film's right edge, its
/// ticks' values and title as `freeform render` prints them ([`crate::analysis_args`]).
pub fn curvature_legend(painter: &egui::Painter, shown: Rect, c: &renderer::analysis::CurvatureMap) {
    use crate::analysis_args::{LEGEND_TICKS, legend_title, legend_values};
    let (w, h) = (16.0, (shown.height() * 0.6).clamp(60.0, 420.0));
    let bar = Rect::from_min_size(egui::pos2(shown.right() - w - 92.0, shown.center().y - 0.5 * h), egui::vec2(w, h));
    if bar.left() < shown.left() + 8.0 {
        return;
    }
    let back = bar.expand2(egui::vec2(8.0, 26.0)).with_max_x(shown.right() - 4.0);
    painter.rect_filled(back, 4.0, egui::Color32::from_black_alpha(150));
    let steps = 64;
    for i in 0..steps {
        let t = 1.0 - (i as f64 + 0.5) / steps as f64;
        let y0 = bar.top() + h * i as f32 / steps as f32;
        let slice =
            Rect::from_min_max(egui::pos2(bar.left(), y0), egui::pos2(bar.right(), y0 + h / steps as f32 + 0.5));
        let rgb = renderer::analysis::ramp(t);
        let byte = |x: f64| (renderer::film::linear_to_srgb(x as f32) * 255.0).round().clamp(0.0, 255.0) as u8;
        painter.rect_filled(slice, 0.0, egui::Color32::from_rgb(byte(rgb.x), byte(rgb.y), byte(rgb.z)));
    }
    painter.rect_stroke(bar, 0.0, egui::Stroke::new(1.0, egui::Color32::WHITE), egui::StrokeKind::Outside);
    let font = egui::FontId::monospace(11.0);
    for (t, v) in LEGEND_TICKS.iter().zip(legend_values(c)) {
        let y = bar.bottom() - h * *t as f32;
        painter
            .line_segment([egui::pos2(bar.right(), y), egui::pos2(bar.right() + 4.0, y)], (1.0, egui::Color32::WHITE));
        painter.text(
            egui::pos2(bar.right() + 6.0, y),
            egui::Align2::LEFT_CENTER,
            v,
            font.clone(),
            egui::Color32::WHITE,
        );
    }
    painter.text(
        egui::pos2(back.right() - 2.0, back.top() + 2.0),
        egui::Align2::RIGHT_TOP,
        legend_title(c),
        egui::FontId::proportional(11.0),
        egui::Color32::WHITE,
    );
}

/// A camera that shows all of `b` in an image `aspect` wide, looking the way `cam` looks.
pub fn frame_all(cam: &Camera, b: &Aabb, aspect: f64) -> Camera {
    if b.is_empty() {
        return *cam;
    }
    let from = (cam.eye - cam.target).normalize_or(DVec3::new(1.0, 0.8, 1.6));
    Camera { orthographic: cam.orthographic, ..Camera::framing_in(b, from, cam.up, cam.fov_y, aspect) }
}

/// The selection's colour in the viewport.
pub const SELECTION: [u8; 3] = [255, 150, 30];

/// Tints the pixels showing a patch marked in `selected` a quarter of the way to
/// [`SELECTION`] and paints their outline (where a neighbour shows anything else) in it, on the
/// film's sRGB bytes `rgb` (`width` pixels a row; `aux` gives each pixel's patch).
pub fn highlight(rgb: &mut [u8], aux: &[PixelAux], width: usize, selected: &[bool]) {
    let sel = |i: usize| aux.get(i).is_some_and(|a| selected.get(a.patch as usize).copied().unwrap_or(false));
    let height = aux.len() / width.max(1);
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            if !sel(i) {
                continue;
            }
            let edge = x == 0
                || y == 0
                || x + 1 == width
                || y + 1 == height
                || !sel(i - 1)
                || !sel(i + 1)
                || !sel(i - width)
                || !sel(i + width);
            for (c, s) in rgb[3 * i..3 * i + 3].iter_mut().zip(SELECTION) {
                *c = if edge { s } else { ((3 * *c as u16 + s as u16) / 4) as u8 };
            }
        }
    }
}

/// The colour of cutting planes and their cuts in the viewport.
pub const CUT: [u8; 3] = [40, 220, 255];

/// Paints the pixels whose surface point lies within a pixel's width of a cutting plane:
/// the edges the planes cut (the surface point from the pixel's depth along its camera ray).
pub fn cut_edges(rgb: &mut [u8], film: &FilmView, camera: &Camera, planes: &[ClipPlane]) {
    let (w, h) = (film.width, film.height);
    let frame = camera.frame(w, h);
    for (i, a) in film.aux.iter().enumerate() {
        if !a.depth.is_finite() {
            continue;
        }
        let (x, y) = ((i as u32 % w) as f64 + 0.5, (i as u32 / w) as f64 + 0.5);
        let (ray, next) = (frame.ray(x, y), frame.ray(x + 1.0, y));
        let t = a.depth as f64;
        let p = ray.at(t);
        let pixel = (next.at(t) - p).length();
        if planes.iter().any(|c| ((p - c.point).dot(c.normal.normalize_or_zero())).abs() <= 1.5 * pixel) {
            rgb[3 * i..3 * i + 3].copy_from_slice(&CUT);
        }
    }
}

/// The outline of plane `c` within box `b` (its section, in order around it); empty where it
/// misses the box.
pub fn plane_section(c: &ClipPlane, b: &Aabb) -> Vec<DVec3> {
    let n = c.normal.normalize_or_zero();
    let k = b.corners();
    let side = k.map(|p| (p - c.point).dot(n));
    let mut pts = Vec::new();
    for (i, j) in (0..8).flat_map(|i| [1, 2, 4].map(move |bit| (i, i ^ bit))).filter(|(i, j)| i < j) {
        if (side[i] <= 0.0) != (side[j] <= 0.0) {
            pts.push(k[i] + (k[j] - k[i]) * (side[i] / (side[i] - side[j])));
        }
    }
    if pts.len() < 3 {
        return Vec::new();
    }
    let centre = pts.iter().sum::<DVec3>() / pts.len() as f64;
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    pts.sort_by(|a, b| {
        let angle = |p: &DVec3| (*p - centre).dot(v).atan2((*p - centre).dot(u));
        angle(a).total_cmp(&angle(b))
    });
    pts
}

/// The largest rectangle of the film's aspect centred in `rect` (the rest is bars).
pub fn letterboxed(rect: Rect, film: [u32; 2]) -> Rect {
    let aspect = film[0].max(1) as f32 / film[1].max(1) as f32;
    let (w, h) = if rect.width() > rect.height() * aspect {
        (rect.height() * aspect, rect.height())
    } else {
        (rect.width(), rect.width() / aspect)
    };
    Rect::from_center_size(rect.center(), egui::vec2(w, h))
}

/// The standard views along the axes (y up, as the scene files and the default scene are).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    Front,
    Back,
    Left,
    Right,
    Top,
    Bottom,
    Iso,
}

impl View {
    pub const ALL: [View; 7] = [View::Front, View::Back, View::Left, View::Right, View::Top, View::Bottom, View::Iso];

    /// Where the eye is, seen from the target, and the camera's up.
    pub fn direction(self) -> (DVec3, DVec3) {
        match self {
            View::Front => (DVec3::Z, DVec3::Y),
            View::Back => (-DVec3::Z, DVec3::Y),
            View::Left => (-DVec3::X, DVec3::Y),
            View::Right => (DVec3::X, DVec3::Y),
            View::Top => (DVec3::Y, -DVec3::Z),
            View::Bottom => (-DVec3::Y, DVec3::Z),
            View::Iso => (DVec3::ONE, DVec3::Y),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            View::Front => "Front",
            View::Back => "Back",
            View::Left => "Left",
            View::Right => "Right",
            View::Top => "Top",
            View::Bottom => "Bottom",
            View::Iso => "Isometric",
        }
    }

    /// This view of all of `b` with `cam`'s field of view, in an image `aspect` wide.
    pub fn camera(self, cam: &Camera, b: &Aabb, aspect: f64) -> Camera {
        let (from, up) = self.direction();
        if b.is_empty() {
            return *cam;
        }
        Camera { orthographic: cam.orthographic, ..Camera::framing_in(b, from, up, cam.fov_y, aspect) }
    }
}

/// How long a new viewport size must hold before the film takes it: dragging a panel's or the
/// window's edge restarts the render once, when it rests, not on every frame of the drag.
pub const RESIZE_SETTLE: Duration = Duration::from_millis(300);

/// The film as a texture: re-uploaded only when the session has something new.
#[derive(Default)]
pub struct FilmTexture {
    pub texture: Option<TextureHandle>,
    /// (generation, samples per pixel, tiles done) of the uploaded film.
    shown: Option<(u64, u32, u64)>,
    /// Film size of the texture.
    pub size: [u32; 2],
    /// The part of the texture that is the film: all of it, or of a preview-sized texture
    /// the grid's reach beyond the film's edge cut off.
    pub uv: Option<egui::Rect>,
    /// Pixels of the last upload (a moving frame's preview grid: far fewer than the film's).
    pub uploaded_pixels: usize,
    pub uploads: u64,
    /// A viewport size the film does not have yet, and since when it has held.
    resize: Option<([u32; 2], Instant)>,
}

impl FilmTexture {
    /// Whether the film, now `current`, should take the viewport's size `wanted` at `now`:
    /// at once before the first image, else once `wanted` has held for [`RESIZE_SETTLE`]
    /// (meanwhile the old image stays on show, letterboxed).
    pub fn settle(&mut self, current: [u32; 2], wanted: [u32; 2], now: Instant) -> bool {
        if wanted == current {
            self.resize = None;
            return false;
        }
        match self.resize {
            _ if self.texture.is_none() => {}
            Some((size, since)) if size == wanted && now.duration_since(since) >= RESIZE_SETTLE => {}
            Some((size, _)) if size == wanted => return false,
            _ => {
                self.resize = Some((wanted, now));
                return false;
            }
        }
        self.resize = None;
        true
    }

    /// Whether a new size waits to settle (the UI repaints until it does).
    pub fn resizing(&self) -> bool {
        self.resize.is_some()
    }

    /// Whether the session's progress `key` differs from what is on show.
    pub fn is_stale(&self, key: (u64, u32, u64)) -> bool {
        self.shown != Some(key)
    }

    /// Uploads again at the next chance (after a tone mapping change).
    pub fn invalidate(&mut self) {
        self.shown = None;
    }

    /// Uploads `film` tone mapped, the patches marked in `selected` (by patch index) tinted
    /// and outlined, and where `planes` cut the surfaces seen through `camera` drawn.
    ///
    /// A moving frame (the whole preview on show, no pass yet; `preview_stride` from the
    /// session's statistics) is the film's bilinear upscale of one point per block: then only
    /// the block centres are tone mapped and uploaded, and the texture's own bilinear
    /// filtering upscales them again (at 1/3 of the resolution per side, a ninth of the
    /// work; `freeform bench --only session` measures both).
    #[allow(clippy::too_many_arguments)]
    pub fn upload(
        &mut self,
        ctx: &egui::Context,
        film: &FilmView,
        tone: &ToneMap,
        key: (u64, u32, u64),
        selected: &[bool],
        camera: &Camera,
        planes: &[ClipPlane],
        preview_stride: Option<u32>,
    ) {
        let overlays = selected.contains(&true) || !planes.is_empty();
        let (img, uv) = match preview_stride {
            Some(st) if st > 1 && film.preview_done && film.samples_per_pixel == 0 && !overlays => {
                preview_image(film, tone, st)
            }
            _ => {
                let mut rgb = tone.to_srgb8(&film.pixels);
                if selected.contains(&true) {
                    highlight(&mut rgb, &film.aux, film.width as usize, selected);
                }
                if !planes.is_empty() {
                    cut_edges(&mut rgb, film, camera, planes);
                }
                (ColorImage::from_rgb([film.width as usize, film.height as usize], &rgb), None)
            }
        };
        self.uploaded_pixels = img.width() * img.height();
        match &mut self.texture {
            Some(t) => t.set(img, TextureOptions::LINEAR),
            None => self.texture = Some(ctx.load_texture("film", img, TextureOptions::LINEAR)),
        }
        self.uv = uv;
        self.shown = Some(key);
        self.size = [film.width, film.height];
        self.uploads += 1;
    }

    /// Where the texture's film lies in it (texture coordinates).
    pub fn film_uv(&self) -> egui::Rect {
        self.uv.unwrap_or(egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)))
    }
}

/// A moving frame at its preview's resolution: the film at each `stride x stride` block's
/// centre pixel (where the session's bilinear upscale gives the grid point's value: exactly
/// for odd strides, within half a pixel's blend for even ones), tone mapped; and the texture
/// coordinates of the film in it (the last blocks may reach past the film's edge). Drawn
/// with linear filtering, texel `(gx, gy)` centred on `((gx + 0.5) stride, (gy + 0.5)
/// stride)`, as the session places grid points.
pub fn preview_image(film: &FilmView, tone: &ToneMap, stride: u32) -> (ColorImage, Option<egui::Rect>) {
    let (w, h) = (film.width, film.height);
    let (gw, gh) = renderer::render::preview_grid(w, h, stride);
    let mut grid = Vec::with_capacity((gw * gh) as usize);
    for gy in 0..gh {
        let y = (gy * stride + stride / 2).min(h - 1);
        for gx in 0..gw {
            let x = (gx * stride + stride / 2).min(w - 1);
            grid.push(film.pixels[(y * w + x) as usize]);
        }
    }
    let rgb = tone.to_srgb8(&grid);
    let uv = egui::Rect::from_min_max(
        egui::pos2(0.0, 0.0),
        egui::pos2(w as f32 / (gw * stride) as f32, h as f32 / (gh * stride) as f32),
    );
    (ColorImage::from_rgb([gw as usize, gh as usize], &rgb), Some(uv))
}

impl Workbench {
    /// The film, the pick overlay, camera controls and picking.
    pub(super) fn viewport(&mut self, ui: &mut Ui, dt: f32) -> Vec<AppCommand> {
        let mut out = Vec::new();
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        self.viewport_rect = rect;
        // The film follows the viewport's size in pixels, times the render scale.
        let ppp = ui.ctx().pixels_per_point();
        let scale = self.settings.render_scale.clamp(0.05, 1.0);
        let size = [
            ((rect.width() * ppp * scale).round() as u32).clamp(16, 8192),
            ((rect.height() * ppp * scale).round() as u32).clamp(16, 8192),
        ];
        if self.film.settle(self.film_size, size, std::time::Instant::now()) {
            // The scene's camera follows the film's aspect until the view is moved.
            let unmoved = self.camera == renderer::render::scene_camera_in(&self.doc.base, self.aspect());
            self.film_size = size;
            if unmoved {
                out.push(AppCommand::SceneCamera);
            }
            out.push(AppCommand::SessionSettings);
        }
        if self.film.resizing() {
            ui.ctx().request_repaint_after(RESIZE_SETTLE / 4);
        }
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, egui::Color32::from_gray(20));
        if let Some(t) = &self.film.texture {
            painter.image(t.id(), letterboxed(rect, self.film.size), self.film.film_uv(), egui::Color32::WHITE);
        }
        // The film's place in the viewport: where picks and overlays map to its pixels.
        let shown = letterboxed(rect, self.film_size);
        if let Some(p) = &self.pick {
            p.draw_overlay(&painter, shown, &self.camera, &self.patch_inspector.overlay());
        }
        // The cutting planes, outlined where they cross the scene's box.
        if let Some(proj) = inspectors::patch::Projector::new(&self.camera, shown) {
            let stroke = egui::Stroke::new(1.5, egui::Color32::from_rgb(CUT[0], CUT[1], CUT[2]));
            for c in &self.scene.shading.clip_planes {
                let mut pts = plane_section(c, &self.trace.bounds);
                if let Some(&first) = pts.first() {
                    pts.push(first);
                    proj.polyline(&painter, &pts, stroke);
                }
            }
        }
        // The continuity check's failing edges, coloured by the tolerance they fail (drawn over
        // the surfaces, hidden or not); the row picked in its table wider.
        if let Some(proj) = inspectors::patch::Projector::new(&self.camera, shown) {
            for (k, line, colour) in self.continuity.overlay_lines(&self.trace) {
                let picked = self.continuity.selected == Some(k);
                if picked {
                    proj.polyline(&painter, line, egui::Stroke::new(6.0, egui::Color32::WHITE));
                }
                proj.polyline(&painter, line, egui::Stroke::new(if picked { 3.5 } else { 2.0 }, colour));
            }
        }
        if let Some(c) = self.scene.shading.analysis.as_ref().and_then(|a| a.legend()) {
            curvature_legend(&painter, shown, c);
        }
        // The gizmo on the selected part: a press on one of its handles drags it, and neither
        // orbits nor picks.
        let on_gizmo = self.gizmo_input(&response, &painter, &mut out);
        if ui.ctx().input(|i| !i.raw.hovered_files.is_empty()) {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "drop to open",
                egui::FontId::proportional(28.0),
                egui::Color32::WHITE,
            );
        }
        let mut m = Motion { dt, ..Motion::default() };
        if response.dragged_by(PointerButton::Primary) && !on_gizmo {
            m.orbit = response.drag_delta();
        }
        if response.dragged_by(PointerButton::Secondary) || response.dragged_by(PointerButton::Middle) {
            m.pan = response.drag_delta();
        }
        if response.hovered() {
            m.zoom = ui.ctx().input(|i| i.smooth_scroll_delta.y);
        }
        let keys = !ui.ctx().egui_wants_keyboard_input();
        if keys {
            m.fly = ui.ctx().input(Motion::fly_keys);
            if ui.ctx().input(|i| i.key_pressed(Key::F)) {
                out.push(AppCommand::FrameAll);
            }
            if ui.ctx().input(|i| i.key_pressed(Key::O) && !i.modifiers.command) {
                out.push(AppCommand::SetCamera(Camera { orthographic: !self.camera.orthographic, ..self.camera }));
            }
            for (key, mode) in [(Key::G, GizmoMode::Move), (Key::R, GizmoMode::Rotate)] {
                if ui.ctx().input(|i| i.key_pressed(key) && !i.modifiers.command) {
                    out.push(AppCommand::Gizmo(mode));
                }
            }
        }
        if !m.is_still() {
            // The user steers: a move to a bookmark stops, and the view is no longer the bookmark.
            (self.present.transition, self.present.current) = (None, None);
            let size = self.trace.bounds.diagonal().max(1e-9);
            out.push(AppCommand::SetCamera(apply(&self.camera, &m, size, rect.height())));
            ui.ctx().request_repaint();
        }
        if response.clicked()
            && !self.popup_was_open
            && !on_gizmo
            && let Some(pos) = response.interact_pointer_pos()
        {
            let [w, h] = self.film_size;
            let x = (pos.x - shown.left()) / shown.width().max(1.0) * w as f32;
            let y = (pos.y - shown.top()) / shown.height().max(1.0) * h as f32;
            if (0.0..w as f32).contains(&x) && (0.0..h as f32).contains(&y) {
                out.push(AppCommand::Pick { x: x as f64, y: y as f64 });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        Camera::look_at(DVec3::new(0.0, 0.0, 10.0), DVec3::ZERO, DVec3::Y, 40.0)
    }

    #[test]
    fn orbit_keeps_the_distance_and_the_target() {
        let m = Motion { orbit: egui::vec2(120.0, -40.0), ..Motion::default() };
        let c = apply(&cam(), &m, 2.0, 600.0);
        assert_eq!(c.target, DVec3::ZERO);
        assert!(((c.eye - c.target).length() - 10.0).abs() < 1e-9);
        assert!(c.eye.x.abs() > 1.0 && c.eye.y.abs() > 0.5, "{}", c.eye);
    }

    #[test]
    fn pan_moves_eye_and_target_together_and_zoom_dollies() {
        let c = apply(&cam(), &Motion { pan: egui::vec2(100.0, 0.0), ..Motion::default() }, 2.0, 600.0);
        assert!((c.eye - c.target - DVec3::new(0.0, 0.0, 10.0)).length() < 1e-9);
        assert!(c.target.x < 0.0, "dragging right moves the view left: {}", c.target);
        let z = apply(&cam(), &Motion { zoom: 100.0, ..Motion::default() }, 2.0, 600.0);
        assert!(z.eye.z < 10.0 && z.eye.z > 0.0 && z.target == DVec3::ZERO);
    }

    #[test]
    fn flying_forward_moves_along_the_view() {
        let m = Motion { fly: DVec3::Z, dt: 0.5, ..Motion::default() };
        let c = apply(&cam(), &m, 10.0, 600.0);
        assert!((c.eye - DVec3::new(0.0, 0.0, 8.0)).length() < 1e-9, "{}", c.eye);
        assert!((c.target - DVec3::new(0.0, 0.0, -2.0)).length() < 1e-9);
    }

    #[test]
    fn the_selection_is_tinted_inside_and_outlined_at_its_edge() {
        // 5 x 4 pixels: patch 1 (selected) in the middle 3 x 2 block, patch 0 around it.
        let (w, h) = (5, 4);
        let aux: Vec<PixelAux> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let patch = if (1..4).contains(&x) && (1..3).contains(&y) { 1 } else { 0 };
                PixelAux { patch, ..PixelAux::BACKGROUND }
            })
            .collect();
        let mut rgb = vec![100u8; 3 * w * h];
        highlight(&mut rgb, &aux, w, &[false, true]);
        let px = |x: usize, y: usize| [rgb[3 * (y * w + x)], rgb[3 * (y * w + x) + 1], rgb[3 * (y * w + x) + 2]];
        assert_eq!(px(0, 0), [100; 3], "not selected: untouched");
        assert_eq!(px(1, 1), SELECTION, "every pixel of a two-row block is at its edge");
        let mut rgb = vec![100u8; 3 * w * h];
        let aux_all: Vec<PixelAux> = (0..w * h).map(|_| PixelAux { patch: 1, ..PixelAux::BACKGROUND }).collect();
        highlight(&mut rgb, &aux_all, w, &[false, true]);
        let inside = [rgb[3 * (w + 1)], rgb[3 * (w + 1) + 1], rgb[3 * (w + 1) + 2]];
        let quarter = |s: u16| ((300 + s) / 4) as u8;
        assert_eq!(inside, [quarter(255), quarter(150), quarter(30)], "tinted a quarter of the way");
        assert_eq!([rgb[0], rgb[1], rgb[2]], SELECTION, "the film's border is an edge");
    }

    #[test]
    fn the_cut_of_a_plane_is_painted_where_the_surface_meets_it() {
        // Looking down -z at the plane z = 0 from 10 away; the cutting plane x = 0 crosses it
        // along the image's middle column.
        let cam = Camera::look_at(DVec3::new(0.0, 0.0, 10.0), DVec3::ZERO, DVec3::Y, 40.0);
        let (w, h) = (21u32, 11u32);
        let frame = cam.frame(w, h);
        let aux = (0..w * h)
            .map(|i| {
                let r = frame.ray((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
                PixelAux { depth: (-r.origin.z / r.dir.z) as f32, ..PixelAux::BACKGROUND }
            })
            .collect();
        let film = FilmView {
            width: w,
            height: h,
            generation: 1,
            shown: true,
            pixels: vec![glam::Vec3::ZERO; (w * h) as usize],
            aux,
            samples_per_pixel: 1,
            converged: true,
            preview_done: false,
        };
        let mut rgb = vec![0u8; 3 * (w * h) as usize];
        cut_edges(&mut rgb, &film, &cam, &[ClipPlane { point: DVec3::ZERO, normal: DVec3::X }]);
        let painted: Vec<u32> = (0..w * h).filter(|&i| rgb[3 * i as usize..3 * i as usize + 3] == CUT).collect();
        assert!(!painted.is_empty() && painted.iter().all(|i| (i % w).abs_diff(w / 2) <= 1), "{painted:?}");
        assert!((0..h).all(|y| painted.contains(&(y * w + w / 2))), "every row's middle pixel");
    }

    #[test]
    fn a_plane_through_a_box_has_its_section_in_order() {
        let b = Aabb { min: DVec3::ZERO, max: DVec3::ONE };
        let c = ClipPlane { point: DVec3::splat(0.5), normal: DVec3::Y };
        let s = plane_section(&c, &b);
        assert_eq!(s.len(), 4);
        assert!(s.iter().all(|p| (p.y - 0.5).abs() < 1e-15));
        // In order around the section: consecutive corners are a side (length 1) apart.
        for k in 0..4 {
            assert!(((s[k] - s[(k + 1) % 4]).length() - 1.0).abs() < 1e-12, "{s:?}");
        }
        // A diagonal plane cuts a hexagon; one outside the box, nothing.
        let hex = plane_section(&ClipPlane { point: DVec3::splat(0.5), normal: DVec3::ONE }, &b);
        assert_eq!(hex.len(), 6);
        assert!(plane_section(&ClipPlane { point: DVec3::splat(2.0), normal: DVec3::X }, &b).is_empty());
    }

    #[test]
    fn the_film_keeps_its_aspect_in_any_viewport() {
        let r = Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(400.0, 300.0));
        assert_eq!(letterboxed(r, [800, 600]), r);
        let wide = letterboxed(r, [200, 50]);
        assert_eq!((wide.width(), wide.height(), wide.center()), (400.0, 100.0, r.center()));
        let tall = letterboxed(r, [100, 300]);
        assert_eq!((tall.width(), tall.height(), tall.center()), (100.0, 300.0, r.center()));
    }

    #[test]
    fn a_new_size_takes_effect_once_it_has_held() {
        let t0 = Instant::now();
        let mut f = FilmTexture::default();
        assert!(f.settle([320, 240], [640, 480], t0), "before the first image: at once");
        // With an image on show: only once the new size has held for the settle time.
        let ctx = egui::Context::default();
        f.texture =
            Some(ctx.load_texture("film", ColorImage::filled([4, 3], egui::Color32::BLACK), TextureOptions::LINEAR));
        let later = |ms: u64| t0 + Duration::from_millis(ms);
        assert!(!f.settle([320, 240], [320, 240], t0) && !f.resizing());
        assert!(!f.settle([320, 240], [500, 240], later(0)) && f.resizing());
        assert!(!f.settle([320, 240], [600, 240], later(200)), "still moving: the clock starts again");
        assert!(!f.settle([320, 240], [600, 240], later(450)));
        assert!(f.settle([320, 240], [600, 240], later(500)) && !f.resizing());
    }

    #[test]
    fn standard_views_frame_the_box_from_their_side_in_any_aspect() {
        let b = Aabb { min: DVec3::new(-1.0, 0.0, -2.0), max: DVec3::new(3.0, 1.0, 2.0) };
        for aspect in [0.5, 1.0, 2.0] {
            for v in View::ALL {
                let c = v.camera(&cam(), &b, aspect);
                let (from, _) = v.direction();
                assert!(((c.eye - c.target).normalize() - from.normalize()).length() < 1e-12, "{v:?}");
                assert_eq!(c.target, b.center());
                // Every corner projects inside the image.
                let (w, u, up) = {
                    let w = (c.eye - c.target).normalize();
                    let u = c.up.cross(w).normalize();
                    (w, u, w.cross(u))
                };
                let h = (0.5 * c.fov_y.to_radians()).tan();
                for p in b.corners() {
                    let d = p - c.eye;
                    let z = -d.dot(w);
                    assert!(z > 0.0);
                    assert!((d.dot(u) / z).abs() <= h * aspect && (d.dot(up) / z).abs() <= h, "{v:?} {aspect}");
                }
            }
        }
    }
}
