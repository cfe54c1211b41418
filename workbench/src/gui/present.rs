//! Design reviews: camera bookmarks (keys 1 to 9), timed transitions between views that ease
//! in and out and end exactly on the bookmark, a turntable, and the full-screen presentation
//! mode (panels hidden, a caption naming the bookmark and the material variant).

use egui::{Key, Ui};
use import::scene_file::Bookmark;
use renderer::camera::Camera;
use renderer::glam::{DQuat, DVec3};

use super::Workbench;
use super::command::AppCommand;

/// A camera move from one view to another over `duration` seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    pub from: Camera,
    pub to: Camera,
    pub elapsed: f64,
    pub duration: f64,
}

impl Transition {
    /// Advances by `dt` seconds: the view now, and whether the move is over (then the view is
    /// `to` exactly).
    pub fn step(&mut self, dt: f64) -> (Camera, bool) {
        self.elapsed += dt.max(0.0);
        if !(self.elapsed < self.duration) {
            return (self.to, true);
        }
        (between(&self.from, &self.to, ease(self.elapsed / self.duration)), false)
    }
}

/// Ease in and out (smoothstep): no jolt at either end.
pub fn ease(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The view `s` of the way from `a` to `b`: the target along the line between, the eye
/// around it (its direction turned on the great circle, its distance geometric, so a move
/// from far to near slows as it nears), up and field of view in step; `b` itself at `s = 1`.
pub fn between(a: &Camera, b: &Camera, s: f64) -> Camera {
    if s >= 1.0 {
        return *b;
    }
    let (oa, ob) = (a.eye - a.target, b.eye - b.target);
    let (la, lb) = (oa.length(), ob.length());
    let target = a.target.lerp(b.target, s);
    let turn = DQuat::from_rotation_arc(oa / la, ob / lb);
    let dir = DQuat::IDENTITY.slerp(turn, s) * (oa / la);
    let dist = la * (lb / la).powf(s);
    let up = a.up.normalize().lerp(b.up.normalize(), s).normalize_or(b.up);
    let cam = Camera {
        eye: target + dir * dist,
        target,
        up,
        fov_y: a.fov_y + (b.fov_y - a.fov_y) * s,
        orthographic: if s < 0.5 { a.orthographic } else { b.orthographic },
    };
    if cam.eye.is_finite() && cam.up.cross(cam.eye - cam.target).length() > 0.0 { cam } else { *b }
}

/// `cam` turned by `degrees` about the vertical through its target (the turntable).
pub fn turned(cam: &Camera, degrees: f64) -> Camera {
    let axis = if cam.up.length() > 0.0 { cam.up.normalize() } else { DVec3::Y };
    let q = DQuat::from_axis_angle(axis, degrees.to_radians());
    Camera { eye: cam.target + q * (cam.eye - cam.target), ..*cam }
}

/// The presenter's state.
#[derive(Clone, Debug, Default)]
pub struct Presenter {
    pub transition: Option<Transition>,
    /// The bookmark gone to last (the caption names it); cleared when the view is moved.
    pub current: Option<usize>,
    pub turntable: bool,
    /// Full screen, panels hidden.
    pub presenting: bool,
    /// The name typed for the next bookmark.
    pub new_name: String,
    /// Whether the window was last asked to be full screen.
    pub full_screen: bool,
}

impl Workbench {
    /// Goes to bookmark `k` in a timed transition.
    pub fn go_to_bookmark(&mut self, k: usize) {
        let Some(b) = self.doc.bookmarks.get(k) else { return };
        let duration = self.settings.transition_seconds.clamp(0.0, 30.0) as f64;
        self.present.transition = Some(Transition { from: self.camera, to: b.camera, elapsed: 0.0, duration });
        self.present.current = Some(k);
        self.status = format!("view {}: {}", k + 1, b.name);
    }

    /// Moves the camera on: the transition or the turntable, `dt` seconds later.
    pub(super) fn step_presenter(&mut self, dt: f64) {
        if let Some(t) = &mut self.present.transition {
            let (cam, done) = t.step(dt);
            if done {
                self.present.transition = None;
            }
            self.set_camera(cam);
        } else if self.present.turntable {
            let cam = turned(&self.camera, self.settings.turntable_degrees_per_second as f64 * dt);
            self.set_camera(cam);
        }
    }

    /// Whether the camera is moving by itself (the UI keeps repainting).
    pub fn presenter_moving(&self) -> bool {
        self.present.transition.is_some() || self.present.turntable
    }

    /// The variant's name as the caption shows it.
    pub fn variant_name(&self) -> &str {
        self.doc.variant.and_then(|v| self.doc.base.shading.variants.get(v)).map_or("scene materials", |v| &v.name)
    }

    /// The presenter's keys: 1 to 9 go to a bookmark, T turns the turntable on or off, F5
    /// presents, Escape ends it, and in presentation the arrow keys (or V, Shift+V) step
    /// through the variants.
    pub(super) fn presenter_keys(&self, ctx: &egui::Context) -> Vec<AppCommand> {
        if self.prompt.is_some() || self.browser.is_some() || ctx.egui_wants_keyboard_input() {
            return Vec::new();
        }
        let mut out = Vec::new();
        const NUMBERS: [Key; 9] =
            [Key::Num1, Key::Num2, Key::Num3, Key::Num4, Key::Num5, Key::Num6, Key::Num7, Key::Num8, Key::Num9];
        ctx.input(|i| {
            if i.modifiers.command {
                return;
            }
            for (k, key) in NUMBERS.iter().enumerate() {
                if i.key_pressed(*key) && k < self.doc.bookmarks.len() {
                    out.push(AppCommand::GoToBookmark(k));
                }
            }
            if i.key_pressed(Key::T) {
                out.push(AppCommand::Turntable(!self.present.turntable));
            }
            if i.key_pressed(Key::F5) {
                out.push(AppCommand::Present(!self.present.presenting));
            }
            if self.present.presenting {
                if i.key_pressed(Key::Escape) {
                    out.push(AppCommand::Present(false));
                }
                let back = i.key_pressed(Key::ArrowLeft) || (i.key_pressed(Key::V) && i.modifiers.shift);
                let on = i.key_pressed(Key::ArrowRight) || (i.key_pressed(Key::V) && !i.modifiers.shift);
                if back || on {
                    out.push(AppCommand::SetVariant(self.next_variant(if on { 1 } else { -1 })));
                }
            }
        });
        out
    }

    /// The variant `step` places after the one shown, the scene's own materials counting as
    /// one, round the list.
    pub fn next_variant(&self, step: i64) -> Option<usize> {
        let n = self.doc.base.shading.variants.len() as i64 + 1;
        let now = self.doc.variant.map_or(0, |v| v as i64 + 1);
        let k = (now + step).rem_euclid(n);
        (k > 0).then(|| (k - 1) as usize)
    }

    /// Presentation mode: the film alone, full screen, with the caption.
    pub(super) fn presentation(&mut self, ui: &mut Ui, dt: f32) -> Vec<AppCommand> {
        let mut out = Vec::new();
        egui::CentralPanel::no_frame().show(ui, |ui| {
            out.extend(self.viewport(ui, dt));
            let rect = self.viewport_rect;
            let view = self.present.current.and_then(|k| self.doc.bookmarks.get(k)).map(|b| b.name.as_str());
            let caption = match view {
                Some(v) => format!("{v}  ·  {}", self.variant_name()),
                None => self.variant_name().to_owned(),
            };
            let at = egui::pos2(rect.center().x, rect.bottom() - 28.0);
            let font = egui::FontId::proportional(22.0);
            let galley = ui.painter().layout_no_wrap(caption.clone(), font.clone(), egui::Color32::WHITE);
            let back = egui::Rect::from_center_size(at, galley.size() + egui::vec2(24.0, 10.0));
            ui.painter().rect_filled(back, 6.0, egui::Color32::from_black_alpha(150));
            ui.painter().text(at, egui::Align2::CENTER_CENTER, &caption, font, egui::Color32::WHITE);
            // The caption as a widget too, for screen readers and the tests.
            ui.put(back, egui::Label::new(egui::RichText::new(caption).color(egui::Color32::TRANSPARENT)));
        });
        out
    }

    /// The Views tab: the bookmarks (go, delete), the current view saved as a new one, the
    /// transition's length, the turntable and presentation mode.
    pub(super) fn views_panel(&mut self, ui: &mut Ui) -> Vec<AppCommand> {
        let mut out = Vec::new();
        ui.heading("Views");
        if self.doc.bookmarks.is_empty() {
            ui.weak("no bookmarks yet: add the current view below ([[bookmark]] in scene files)");
        }
        for (k, b) in self.doc.bookmarks.iter().enumerate() {
            ui.horizontal(|ui| {
                let key = if k < 9 { format!("{}", k + 1) } else { " ".into() };
                let current = self.present.current == Some(k);
                if ui.selectable_label(current, format!("{key}  {}", b.name)).clicked() {
                    out.push(AppCommand::GoToBookmark(k));
                }
                let r = ui.small_button("x").on_hover_text(format!("delete the bookmark {}", b.name));
                r.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, format!("delete {}", b.name)));
                if r.clicked() {
                    out.push(AppCommand::DeleteBookmark(k));
                }
            });
        }
        ui.horizontal(|ui| {
            let field = egui::TextEdit::singleline(&mut self.present.new_name).hint_text("name").desired_width(120.0);
            let r = ui.add(field);
            let enter = r.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter));
            if ui.button("Add the current view").clicked() || enter {
                let name = self.present.new_name.trim().to_owned();
                let name = if name.is_empty() { format!("view {}", self.doc.bookmarks.len() + 1) } else { name };
                out.push(AppCommand::AddBookmark(name));
                self.present.new_name.clear();
            }
        });
        ui.separator();
        ui.add(egui::Slider::new(&mut self.settings.transition_seconds, 0.0..=10.0).suffix(" s").text("transition"));
        let mut on = self.present.turntable;
        if ui.checkbox(&mut on, "Turntable (T)").changed() {
            out.push(AppCommand::Turntable(on));
        }
        let speed = egui::Slider::new(&mut self.settings.turntable_degrees_per_second, -90.0..=90.0);
        ui.add(speed.suffix(" °/s").text("turntable speed"));
        if ui.button("Present (F5)").on_hover_text("full screen, the panels hidden; Escape ends it").clicked() {
            out.push(AppCommand::Present(true));
        }
        out
    }

    /// Carries out a presenter's command.
    pub(super) fn apply_presenter(&mut self, c: AppCommand) {
        match c {
            AppCommand::GoToBookmark(k) => self.go_to_bookmark(k),
            AppCommand::AddBookmark(name) => {
                let mut name = name;
                let mut n = 2;
                let base = name.clone();
                while self.doc.bookmarks.iter().any(|b| b.name == name) {
                    name = format!("{base} ({n})");
                    n += 1;
                }
                self.status = format!("bookmark {name} added");
                self.doc.bookmarks.push(Bookmark { name, camera: self.camera });
                self.present.current = Some(self.doc.bookmarks.len() - 1);
            }
            AppCommand::DeleteBookmark(k) if k < self.doc.bookmarks.len() => {
                let b = self.doc.bookmarks.remove(k);
                self.status = format!("bookmark {} deleted", b.name);
                self.present.current = match self.present.current {
                    Some(c) if c == k => None,
                    Some(c) if c > k => Some(c - 1),
                    c => c,
                };
            }
            AppCommand::Turntable(on) => {
                self.present.turntable = on;
                self.present.transition = None;
            }
            AppCommand::Present(on) => {
                self.present.presenting = on;
                self.status = if on { "presenting: Escape ends it".into() } else { "presentation ended".into() };
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cams() -> (Camera, Camera) {
        let a = Camera::look_at(DVec3::new(4.0, 1.0, 0.0), DVec3::ZERO, DVec3::Y, 35.0);
        let b = Camera::look_at(DVec3::new(0.3, 2.0, -9.0), DVec3::new(0.5, 0.2, 0.1), DVec3::Y, 50.0);
        (a, b)
    }

    #[test]
    fn a_transition_starts_at_one_view_ends_exactly_on_the_other_and_eases() {
        let (a, b) = cams();
        assert_eq!(between(&a, &b, 0.0).target, a.target);
        assert!((between(&a, &b, 0.0).eye - a.eye).length() < 1e-12);
        let mut t = Transition { from: a, to: b, elapsed: 0.0, duration: 1.0 };
        let mut steps = Vec::new();
        loop {
            let (c, done) = t.step(1.0 / 30.0);
            steps.push(c);
            if done {
                break;
            }
        }
        assert_eq!(steps.last(), Some(&b), "exactly the bookmark");
        assert!(steps.len() >= 30 && steps.len() <= 32);
        // Slow at both ends, fastest in the middle.
        let d = |i: usize| (steps[i + 1].eye - steps[i].eye).length();
        assert!(d(0) < d(14) && d(steps.len() - 3) < d(14), "{} {} {}", d(0), d(14), d(steps.len() - 3));
        // The eye keeps between the two distances from the target (never through the model).
        for c in &steps {
            let r = (c.eye - c.target).length();
            assert!(r >= 4.0 - 1e-9 && r <= (b.eye - b.target).length() + 1e-9, "{r}");
        }
    }

    #[test]
    fn the_turntable_keeps_the_distance_and_height() {
        let (a, _) = cams();
        let c = turned(&a, 90.0);
        assert!((c.eye - DVec3::new(0.0, 1.0, -4.0)).length() < 1e-12, "{}", c.eye);
        assert_eq!(c.target, a.target);
        assert!((turned(&c, -90.0).eye - a.eye).length() < 1e-12);
    }
}
