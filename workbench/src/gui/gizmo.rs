//! The move/rotate gizmo drawn over the viewport for the selected part: three axis arrows
//! (move: drag along the axis) or three rings (rotate about the axis through the part's
//! centre), projected as the viewport's other overlays are ([`Projector`]).
//!
//! A drag follows the pointer exactly: a move keeps the grabbed point of the arrow's line under
//! the pointer's ray (the closest point of the line to it), a rotation the angle of the
//! pointer's ray where it meets the ring's plane (seen edge on: the angle on screen). Values
//! snap as the scene panel's fields do ([`Snap`]), ten times finer with Ctrl held.

use egui::{Color32, Painter, Pos2, Rect, Response, Stroke};
use glam::{DMat3, DQuat, DVec3, EulerRot};
use inspectors::patch::Projector;
use renderer::camera::Camera;
use renderer::math::Ray;

use super::Workbench;
use super::command::AppCommand;
use super::doc::euler_matrix;
use super::viewport::letterboxed;

/// What a drag on the gizmo does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GizmoMode {
    /// Arrows: translate along x, y or z.
    #[default]
    Move,
    /// Rings: rotate about x, y or z through the part's centre.
    Rotate,
}

impl GizmoMode {
    pub fn name(self) -> &'static str {
        match self {
            GizmoMode::Move => "Move",
            GizmoMode::Rotate => "Rotate",
        }
    }
}

/// How placements snap: lengths to a thousandth of the scene's size (rounded down to a power
/// of ten), angles to half degrees. The scene panel's fields and the gizmo use it alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snap {
    /// The length step, in the model's units.
    pub length: f64,
    /// The angle step in degrees.
    pub angle: f64,
}

impl Snap {
    /// The steps for a scene `size` across (its box's diagonal).
    pub fn for_size(size: f64) -> Snap {
        let length = 10f64.powf((size * 1e-3).log10().floor());
        Snap { length: if length.is_finite() && length > 0.0 { length } else { 1e-3 }, angle: 0.5 }
    }

    /// Ten times finer (Ctrl held while dragging the gizmo).
    pub fn finer(self) -> Snap {
        Snap { length: self.length * 0.1, angle: self.angle * 0.1 }
    }

    pub fn snap_length(&self, v: f64) -> f64 {
        (v / self.length).round() * self.length
    }

    pub fn snap_angle(&self, degrees: f64) -> f64 {
        (degrees / self.angle).round() * self.angle
    }

    /// The decimals a length snapped so shows.
    pub fn decimals(&self) -> usize {
        (-self.length.log10()).round().max(0.0) as usize
    }
}

/// One of the six handles: an arrow or a ring, about axis 0 (x), 1 (y) or 2 (z).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Handle {
    pub mode: GizmoMode,
    pub axis: usize,
}

/// Arrows are this long on screen (points), and the rings this wide across their radius.
pub const SIZE: f32 = 90.0;
/// A pointer within this many points of a handle grabs it.
const GRAB: f32 = 7.0;
/// Points on a ring.
const RING: usize = 64;

const AXIS_COLOURS: [Color32; 3] =
    [Color32::from_rgb(235, 70, 70), Color32::from_rgb(80, 210, 80), Color32::from_rgb(80, 130, 255)];
const HOT: Color32 = Color32::from_rgb(255, 230, 60);
pub const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// The gizmo as seen this frame: about `centre`, through `camera`, with the film shown in `shown`.
pub struct Gizmo {
    pub centre: DVec3,
    /// World length of the arrows and radius of the rings (about [`SIZE`] points on screen).
    pub length: f64,
    camera: Camera,
    shown: Rect,
    proj: Projector,
}

impl Gizmo {
    /// `None` where the centre is behind the camera or the projection degenerates.
    pub fn new(camera: &Camera, shown: Rect, centre: DVec3) -> Option<Gizmo> {
        let proj = Projector::new(camera, shown)?;
        let c = proj.project(centre)?;
        // The world length one point stands for at the centre, across the view (no foreshortening).
        let w = (camera.eye - camera.target).normalize_or_zero();
        let across = camera.up.cross(w).normalize_or_zero();
        let probe = (camera.eye - centre).length().max(1e-12) * 1e-3;
        let px = (proj.project(centre + across * probe)? - c).length() as f64;
        let length = SIZE as f64 * probe / px;
        (px > 0.0 && length.is_finite()).then_some(Gizmo { centre, length, camera: *camera, shown, proj })
    }

    /// The centre on screen.
    pub fn origin(&self) -> Option<Pos2> {
        self.proj.project(self.centre)
    }

    /// The arrow of `axis` on screen: centre and tip.
    pub fn arrow(&self, axis: usize) -> Option<(Pos2, Pos2)> {
        Some((self.origin()?, self.proj.project(self.centre + unit(axis) * self.length)?))
    }

    /// The ring about `axis`: its points in the world, starting on the next axis.
    fn ring_points(&self, axis: usize) -> Vec<DVec3> {
        let (a, b) = (unit((axis + 1) % 3), unit((axis + 2) % 3));
        (0..=RING)
            .map(|i| {
                let t = i as f64 / RING as f64 * std::f64::consts::TAU;
                self.centre + (a * t.cos() + b * t.sin()) * self.length
            })
            .collect()
    }

    /// The ring about `axis` on screen (points behind the camera left out).
    pub fn ring(&self, axis: usize) -> Vec<Pos2> {
        self.ring_points(axis).into_iter().filter_map(|p| self.proj.project(p)).collect()
    }

    /// A point on `h` to grab it by: 70 % along an arrow, or on a ring an eighth of a turn
    /// from its start (clear of the other rings in a standard view).
    pub fn grab_point(&self, h: Handle) -> Option<Pos2> {
        match h.mode {
            GizmoMode::Move => self.arrow(h.axis).map(|(c, t)| c + 0.7 * (t - c)),
            GizmoMode::Rotate => self.proj.project(self.ring_points(h.axis)[RING / 8]),
        }
    }

    /// The handle of `mode` under `pos`, the nearest one within [`GRAB`] points.
    pub fn hit(&self, mode: GizmoMode, pos: Pos2) -> Option<Handle> {
        let dist = |axis: usize| match mode {
            GizmoMode::Move => self.arrow(axis).map_or(f32::INFINITY, |(c, t)| segment_distance(pos, c, t)),
            GizmoMode::Rotate => {
                self.ring(axis).windows(2).map(|w| segment_distance(pos, w[0], w[1])).fold(f32::INFINITY, f32::min)
            }
        };
        (0..3)
            .map(|axis| (dist(axis), axis))
            .filter(|(d, _)| *d <= GRAB)
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, axis)| Handle { mode, axis })
    }

    /// Draws the handles of `mode`, `hot` (hovered or dragged) highlighted.
    pub fn paint(&self, painter: &Painter, mode: GizmoMode, hot: Option<Handle>) {
        let colour = |axis: usize| if hot == Some(Handle { mode, axis }) { HOT } else { AXIS_COLOURS[axis] };
        match mode {
            GizmoMode::Move => {
                for (axis, name) in AXIS_NAMES.iter().enumerate() {
                    let Some((c, t)) = self.arrow(axis) else { continue };
                    let d = t - c;
                    if d.length() < 1.0 {
                        continue; // seen end on
                    }
                    let stroke = Stroke::new(2.5, colour(axis));
                    painter.line_segment([c, t], stroke);
                    let (along, across) = (d.normalized() * 12.0, d.normalized().rot90() * 5.0);
                    painter.add(egui::Shape::convex_polygon(
                        vec![t + along * 0.6, t - along * 0.4 + across, t - along * 0.4 - across],
                        colour(axis),
                        Stroke::NONE,
                    ));
                    painter.text(
                        t + along * 0.9,
                        egui::Align2::CENTER_CENTER,
                        name,
                        egui::FontId::proportional(13.0),
                        colour(axis),
                    );
                }
            }
            GizmoMode::Rotate => {
                for axis in 0..3 {
                    self.proj.polyline(painter, &self.ring_points(axis), Stroke::new(2.0, colour(axis)));
                }
            }
        }
        if let Some(c) = self.origin() {
            painter.circle_filled(c, 3.0, Color32::WHITE);
        }
    }

    /// The camera ray through viewport point `pos`.
    fn ray(&self, pos: Pos2) -> Ray {
        // A frame of the shown rectangle's aspect, fine enough that its pixels are points'
        // fractions.
        let (w, h) = (self.shown.width().max(1e-3) as f64, self.shown.height().max(1e-3) as f64);
        let width = 1 << 20;
        let height = ((width as f64 * h / w).round() as u32).max(1);
        let frame = self.camera.frame(width, height);
        let scale = width as f64 / w;
        frame.ray((pos.x - self.shown.left()) as f64 * scale, (pos.y - self.shown.top()) as f64 * scale)
    }

    /// How far along `axis` (world units) dragging from `from` to `to` moves the arrow's
    /// grabbed point; `None` where the pointer's ray runs along the axis.
    pub fn along(&self, axis: usize, from: Pos2, to: Pos2) -> Option<f64> {
        let s = |p: Pos2| closest_on_line(self.centre, unit(axis), &self.ray(p));
        Some(s(to)? - s(from)?)
    }

    /// The angle in degrees (right-handed about `axis`, in -180..180) that dragging from
    /// `from` to `to` turns the ring by.
    pub fn turn(&self, axis: usize, from: Pos2, to: Pos2) -> Option<f64> {
        let n = unit(axis);
        let (a, b) = (unit((axis + 1) % 3), unit((axis + 2) % 3));
        let in_plane = |p: Pos2| {
            let r = self.ray(p);
            let facing = r.dir.normalize_or_zero().dot(n);
            // Seen nearly edge on, the plane's points run off to infinity: the angle on screen.
            if facing.abs() < 0.15 {
                return None;
            }
            let t = (self.centre - r.origin).dot(n) / r.dir.dot(n);
            let q = r.at(t) - self.centre;
            (t > 0.0 && q.is_finite()).then(|| q.dot(b).atan2(q.dot(a)))
        };
        let angle = match (in_plane(from), in_plane(to)) {
            (Some(p), Some(q)) => q - p,
            _ => {
                // On screen about the projected centre (y down), its sense by which way the
                // axis points: towards the eye, counter-clockwise on screen is positive.
                let c = self.origin()?;
                let (u, v) = (from - c, to - c);
                let screen = (-v.y).atan2(v.x) - (-u.y).atan2(u.x);
                let towards = if self.camera.orthographic {
                    self.camera.eye - self.camera.target
                } else {
                    self.camera.eye - self.centre
                };
                towards.dot(n).signum() * screen as f64
            }
        };
        let deg = angle.to_degrees();
        let wrapped = (deg + 180.0).rem_euclid(360.0) - 180.0;
        wrapped.is_finite().then_some(wrapped)
    }
}

/// The gizmo's mode, and the drag on it.
#[derive(Default)]
pub struct GizmoState {
    pub mode: GizmoMode,
    /// The drag under way, from the press on a handle until the button is released.
    pub drag: Option<GizmoDrag>,
    /// The last press of the primary button began on a handle: the viewport neither orbits
    /// nor picks until the next press.
    pub pressed_on: Option<Handle>,
}

/// A drag on a handle: what it began with.
pub struct GizmoDrag {
    pub handle: Handle,
    pub part: usize,
    /// Where the press was.
    pub from: Pos2,
    /// The part's placement when it began.
    pub rotate: DVec3,
    pub translate: DVec3,
    /// The gizmo as it was (drags are measured against it while the part moves).
    pub gizmo: Gizmo,
    pub snap: Snap,
    /// What the drag does so far, in the document's units ("x +0.125 in").
    pub readout: String,
}

impl Workbench {
    /// The gizmo on the selected part as the viewport shows it now; `None` without a
    /// selection, for a hidden part, or out of view.
    pub fn gizmo(&self) -> Option<Gizmo> {
        let p = self.selected_part.and_then(|k| self.doc.parts.get(k)).filter(|p| p.visible)?;
        let centre = p.centre + p.translate;
        let shown = letterboxed(self.viewport_rect, self.film_size);
        centre.is_finite().then(|| Gizmo::new(&self.camera, shown, centre)).flatten()
    }

    /// The gizmo's share of the viewport: draws it, starts a drag on a press on a handle and
    /// turns the drag into the part's placement (one undo step: the edits of one drag
    /// coalesce). True when the last press began on a handle: then the viewport neither
    /// orbits nor picks.
    pub(super) fn gizmo_input(&mut self, response: &Response, painter: &Painter, out: &mut Vec<AppCommand>) -> bool {
        let ctx = response.ctx.clone();
        let g = self.gizmo();
        let mode = self.gizmo_state.mode;
        let (pressed, down, latest, hover, ctrl) = ctx.input(|i| {
            let p = &i.pointer;
            (p.primary_pressed(), p.primary_down(), p.latest_pos(), p.hover_pos(), i.modifiers.command)
        });
        if pressed {
            let from = ctx.input(|i| i.pointer.press_origin());
            let hit = g.as_ref().zip(from).filter(|_| response.hovered()).and_then(|(g, p)| g.hit(mode, p));
            self.gizmo_state.pressed_on = hit;
            if let (Some(handle), Some(from), Some(part)) = (hit, from, self.selected_part)
                && let Some(g) = self.gizmo()
            {
                let p = &self.doc.parts[part];
                let snap =
                    Snap::for_size(if self.trace.bounds.is_empty() { 1.0 } else { self.trace.bounds.diagonal() });
                let (rotate, translate) = (p.rotate, p.translate);
                let readout = String::new();
                self.gizmo_state.drag =
                    Some(GizmoDrag { handle, part, from, rotate, translate, gizmo: g, snap, readout });
            }
        }
        let released = if down { None } else { self.gizmo_state.drag.take() };
        if let Some(d) = released
            && let Some(p) = self.doc.parts.get(d.part)
            && (p.rotate, p.translate) != (d.rotate, d.translate)
        {
            let verb = if d.handle.mode == GizmoMode::Move { "moved" } else { "turned" };
            self.status = format!("{verb} {}: {}", p.part.name, d.readout);
            super::log(&self.status);
        }
        let unit = self.doc.unit_suffix();
        if let Some(d) = &mut self.gizmo_state.drag
            && let Some(to) = latest
            && let Some(p) = self.doc.parts.get(d.part)
        {
            let snap = if ctrl { d.snap.finer() } else { d.snap };
            let k = d.handle.axis;
            let (mut rotate, mut translate) = (d.rotate, d.translate);
            match d.handle.mode {
                GizmoMode::Move => {
                    if let Some(s) = d.gizmo.along(k, d.from, to) {
                        translate[k] = snap.snap_length(d.translate[k] + s);
                        let dec = snap.decimals();
                        let moved = translate[k] - d.translate[k];
                        d.readout = format!("{} {moved:+.dec$}{unit} (at {:.dec$}{unit})", AXIS_NAMES[k], translate[k]);
                    }
                }
                GizmoMode::Rotate => {
                    if let Some(a) = d.gizmo.turn(k, d.from, to) {
                        let a = snap.snap_angle(a);
                        rotate = turned(d.rotate, k, a);
                        let dec = if ctrl { 2 } else { 1 };
                        d.readout = format!("about {} {a:+.dec$}°", AXIS_NAMES[k]);
                    }
                }
            }
            if (rotate, translate) != (p.rotate, p.translate) {
                out.push(AppCommand::PlacePart { part: d.part, rotate, translate });
            }
        }
        // Drawn where the part is now; the handle dragged, or the one under the pointer, lit.
        if let Some(g) = &g {
            let hot = match &self.gizmo_state.drag {
                Some(d) => Some(d.handle),
                None => hover.filter(|_| response.hovered()).and_then(|p| g.hit(mode, p)),
            };
            g.paint(painter, mode, hot);
        }
        if let (Some(d), Some(at)) = (&self.gizmo_state.drag, latest)
            && !d.readout.is_empty()
        {
            let font = egui::FontId::proportional(14.0);
            let galley = painter.layout_no_wrap(d.readout.clone(), font, Color32::WHITE);
            let pos = at + egui::vec2(16.0, -24.0);
            let bg = Rect::from_min_size(pos, galley.size()).expand(3.0);
            painter.rect_filled(bg, 3.0, Color32::from_black_alpha(180));
            painter.galley(pos, galley, Color32::WHITE);
        }
        self.gizmo_state.pressed_on.is_some()
    }
}

/// The unit vector of axis `k` (0, 1, 2: x, y, z).
pub fn unit(k: usize) -> DVec3 {
    match k {
        0 => DVec3::X,
        1 => DVec3::Y,
        _ => DVec3::Z,
    }
}

/// Euler angles in degrees (about x, then y, then z, as parts are placed) after turning a
/// placement of `rotate` by `degrees` about world axis `axis`.
pub fn turned(rotate: DVec3, axis: usize, degrees: f64) -> DVec3 {
    let m = DMat3::from_axis_angle(unit(axis), degrees.to_radians()) * euler_matrix(rotate);
    let (z, y, x) = DQuat::from_mat3(&m).to_euler(EulerRot::ZYX);
    // Rounding noise off (a turn of 15 degrees from none reads 15, not 15.000000000000002).
    DVec3::new(x, y, z).map(|r| (r.to_degrees() * 1e9).round() / 1e9)
}

/// The parameter along the line `p + s d` (`d` unit) of its point closest to ray `r`.
fn closest_on_line(p: DVec3, d: DVec3, r: &Ray) -> Option<f64> {
    let dir = r.dir.normalize_or_zero();
    let b = d.dot(dir);
    let denom = 1.0 - b * b;
    if denom < 1e-6 {
        return None;
    }
    let w0 = p - r.origin;
    let s = (b * dir.dot(w0) - d.dot(w0)) / denom;
    s.is_finite().then_some(s)
}

fn segment_distance(p: Pos2, a: Pos2, b: Pos2) -> f32 {
    let ab = b - a;
    let t = if ab.length_sq() > 0.0 { ((p - a).dot(ab) / ab.length_sq()).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + ab * t)).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn front() -> (Camera, Rect) {
        let cam = Camera::look_at(DVec3::new(0.0, 0.0, 10.0), DVec3::ZERO, DVec3::Y, 40.0);
        (cam, Rect::from_min_size(egui::pos2(0.0, 0.0), egui::vec2(400.0, 300.0)))
    }

    #[test]
    fn snapping_steps_follow_the_scene_size() {
        let s = Snap::for_size(2.5);
        assert_eq!((s.length, s.angle, s.decimals()), (1e-3, 0.5, 3));
        assert!((s.snap_length(0.12349) - 0.123).abs() < 1e-12);
        assert_eq!(s.snap_angle(14.8), 15.0);
        assert_eq!(Snap::for_size(4000.0).length, 1.0);
        assert!((s.finer().length - 1e-4).abs() < 1e-18 && s.finer().angle == 0.05);
        for bad in [0.0, f64::NAN, f64::INFINITY, -1.0] {
            let s = Snap::for_size(bad);
            assert!(s.length.is_finite() && s.length > 0.0, "{bad}: {s:?}");
        }
    }

    #[test]
    fn an_arrow_is_its_screen_size_and_a_drag_along_it_moves_by_what_it_projects_to() {
        let (cam, rect) = front();
        let g = Gizmo::new(&cam, rect, DVec3::ZERO).expect("in view");
        let (c, t) = g.arrow(0).expect("in view");
        assert!(((t - c).length() - SIZE).abs() < 0.01, "{c:?} {t:?}");
        // 30 points right along the x arrow: 30 / SIZE of its length.
        let d = g.along(0, c, c + egui::vec2(30.0, 0.0)).expect("in view");
        assert!((d - g.length * 30.0 / SIZE as f64).abs() < 1e-5 * g.length, "{d}");
        // The z arrow points at the eye: the ray through the centre runs along it.
        assert!(g.along(2, c, c + egui::vec2(30.0, 0.0)).is_none());
        assert!(g.along(2, c + egui::vec2(5.0, 0.0), c + egui::vec2(30.0, 0.0)).is_some());
        assert_eq!(
            g.hit(GizmoMode::Move, g.grab_point(Handle { mode: GizmoMode::Move, axis: 1 }).expect("in view"))
                .map(|h| h.axis),
            Some(1)
        );
        assert_eq!(g.hit(GizmoMode::Move, c + egui::vec2(60.0, 60.0)), None);
    }

    #[test]
    fn a_ring_facing_the_eye_turns_by_the_angle_swept_and_edge_on_by_the_angle_on_screen() {
        let (cam, rect) = front();
        let g = Gizmo::new(&cam, rect, DVec3::ZERO).expect("in view");
        let c = g.origin().expect("in view");
        // The z ring faces the eye: a quarter turn counter-clockwise on screen is +90 about z.
        let a = g.turn(2, c + egui::vec2(50.0, 0.0), c + egui::vec2(0.0, -50.0)).expect("in view");
        assert!((a - 90.0).abs() < 1e-6, "{a}");
        // The y ring is seen edge on: the angle on screen about the centre.
        let grab = g.grab_point(Handle { mode: GizmoMode::Rotate, axis: 2 }).expect("in view");
        assert_eq!(g.hit(GizmoMode::Rotate, grab).map(|h| h.axis), Some(2));
        assert!(g.turn(1, c + egui::vec2(40.0, 0.0), c + egui::vec2(40.0, -5.0)).is_some());
    }

    #[test]
    fn turning_composes_with_the_placement() {
        assert_eq!(turned(DVec3::ZERO, 1, 15.0), DVec3::new(0.0, 15.0, 0.0));
        assert_eq!(turned(DVec3::new(10.0, 0.0, 0.0), 0, 20.0), DVec3::new(30.0, 0.0, 0.0));
        assert_eq!(turned(DVec3::new(0.0, 0.0, 30.0), 2, -45.0), DVec3::new(0.0, 0.0, -15.0));
        // A general one: the same rotation as turning the matrix.
        let r = turned(DVec3::new(20.0, 30.0, 40.0), 0, 25.0);
        let want = DMat3::from_rotation_x(25f64.to_radians()) * euler_matrix(DVec3::new(20.0, 30.0, 40.0));
        assert!((euler_matrix(r) - want).to_cols_array().iter().all(|e| e.abs() < 1e-9), "{r}");
    }
}
