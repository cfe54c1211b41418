//! What the panels, menus, inspectors and the viewport ask of the workbench. They return
//! [`AppCommand`]s and never change the document themselves; [`Workbench::apply`] carries out
//! a frame's commands in one place and then re-renders once: a new `TraceScene` for a geometry
//! change, new shading on the same one otherwise.

use std::path::PathBuf;
use std::sync::Arc;

use glam::DVec3;
use inspectors::Command as Inspect;
use renderer::camera::Camera;
use renderer::scene::{ClipPlane, Light, Material};

use super::dialogs::{Dialog, DialogKind};
use super::gizmo::GizmoMode;
use super::history::EditKey;
use super::viewport::View;
use super::{SideTab, Workbench};

#[derive(Clone, Debug, PartialEq)]
pub enum AppCommand {
    /// Open a model, scene or environment map.
    Open(PathBuf),
    /// Ask for a file (rfd's dialog; the built-in browser where it shows none).
    Dialog(DialogKind),
    /// Ask for a file in the built-in browser.
    Browse(DialogKind),
    /// The file a dialog or the browser gave (`None`: cancelled).
    Chosen(DialogKind, Option<PathBuf>),
    /// Back to the built-in scene.
    DefaultScene,
    CancelJob,
    /// The IGES model on show again, with the conversion now set.
    Reopen,
    SelectPart(Option<usize>),
    /// What the viewport's gizmo on the selected part does.
    Gizmo(GizmoMode),
    SetPartVisible(usize, bool),
    /// Degrees about x, then y, then z about the part's centre, then the translation.
    PlacePart {
        part: usize,
        rotate: DVec3,
        translate: DVec3,
    },
    /// A material for the whole part (`None`: those it was loaded with).
    SetPartMaterial(usize, Option<u32>),
    SetVariant(Option<usize>),
    SetMaterial(usize, Material),
    /// The surface analysis shown in place of the lit image (`None`: lit); not an edit.
    SetAnalysis(Option<renderer::analysis::Analysis>),
    /// Frame the camera on row `k` of the continuity check's table.
    FrameContinuityEdge(usize),
    SetLight(usize, Light),
    SetClipPlanes(Vec<ClipPlane>),
    Inspect(Inspect),
    SetCamera(Camera),
    /// Design reviews ([`super::present`]): a timed move to bookmark k, the current view kept
    /// as a bookmark of this name, a bookmark deleted, the turntable, presentation mode.
    GoToBookmark(usize),
    AddBookmark(String),
    DeleteBookmark(usize),
    Turntable(bool),
    Present(bool),
    /// File > Render still...: the form.
    RenderStill,
    FrameAll,
    /// The selected part framed (everything without a selection).
    FrameSelection,
    /// The scene file's camera, or the one framing the scene.
    SceneCamera,
    /// A standard view of the whole scene.
    View(View),
    /// Inspect what film pixel `(x, y)` sees.
    Pick {
        x: f64,
        y: f64,
    },
    SideTab(SideTab),
    /// The render threads changed: a new session with a new pool.
    RestartSession,
    /// Film size, samples or interleaving changed.
    SessionSettings,
    /// Tone mapping changed: map the film again.
    RemapFilm,
    /// Exposure 0 EV and auto tone mapping.
    ResetView,
    /// The environment map's radiance scale.
    SetEnvironmentIntensity(f32),
    /// Whether camera rays that miss see the map (else the background colour).
    SetEnvironmentBackground(bool),
    Undo,
    Redo,
    /// Save to the scene file opened or saved to, else ask where.
    Save,
    /// Ask where to save the scene file.
    SaveAs,
    /// Close the window (asking first if there are unsaved edits).
    Quit,
    /// The answer to the unsaved-edits prompt.
    Answer(Answer),
}

/// What the unsaved-edits prompt was answered with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Answer {
    /// Save the edits, then go on.
    Save,
    /// Drop the edits and go on.
    Discard,
    /// Stay with the edits.
    Cancel,
}

/// What drops the document's edits, and waits for the prompt's answer when there are unsaved
/// ones.
#[derive(Clone, Debug, PartialEq)]
pub enum Pending {
    Open(PathBuf),
    DefaultScene,
    Reopen,
    Quit,
}

/// What a frame's commands changed, so that it re-renders once.
#[derive(Clone, Copy, Debug, Default)]
struct Changes {
    geometry: bool,
    shading: bool,
}

impl Workbench {
    /// Carries out `commands` in order, then re-renders what they changed.
    pub fn apply(&mut self, commands: impl IntoIterator<Item = AppCommand>) {
        let mut ch = Changes::default();
        for c in commands {
            self.apply_one(c, &mut ch);
        }
        if ch.geometry {
            self.geometry_changed();
        } else if ch.shading {
            self.shading_changed();
        }
    }

    /// Carries out `c`; an edit of the document is recorded for undo.
    fn apply_one(&mut self, c: AppCommand, ch: &mut Changes) {
        let Some((label, key)) = self.edit_of(&c) else {
            return self.apply_other(c, ch);
        };
        let before = self.doc.state();
        self.apply_other(c, ch);
        if self.doc.state() != before {
            self.history.record(label, key, before, self.pointer_down);
        }
    }

    /// What an edit command is called in the Edit menu, and the field it changes; `None`: not
    /// an edit of the document.
    fn edit_of(&self, c: &AppCommand) -> Option<(String, EditKey)> {
        let part = |k: usize| self.doc.parts.get(k).map_or_else(|| format!("part {k}"), |p| p.part.name.clone());
        Some(match c {
            AppCommand::SetPartVisible(k, v) => {
                (format!("{} {}", if *v { "show" } else { "hide" }, part(*k)), ("visible", *k))
            }
            AppCommand::PlacePart { part: k, .. } => (format!("move {}", part(*k)), ("place", *k)),
            AppCommand::SetPartMaterial(k, _) => (format!("material of {}", part(*k)), ("part material", *k)),
            AppCommand::SetVariant(v) => {
                let name =
                    v.and_then(|v| self.doc.base.shading.variants.get(v)).map_or("(scene materials)", |v| &v.name);
                (format!("variant {name}"), ("variant", 0))
            }
            AppCommand::SetMaterial(i, m) => (format!("edit {}", m.name), ("material", *i)),
            AppCommand::SetLight(i, _) => (format!("light {}", i + 1), ("light", *i)),
            AppCommand::SetClipPlanes(_) => ("cutting planes".into(), ("clip", 0)),
            AppCommand::AddBookmark(n) => (format!("add bookmark {n}"), ("bookmark", 0)),
            AppCommand::DeleteBookmark(k) => {
                let name = self.doc.bookmarks.get(*k).map_or("", |b| b.name.as_str());
                (format!("delete bookmark {name}"), ("bookmark", 1))
            }
            AppCommand::Inspect(Inspect::SetLightSamples { .. }) => ("light samples".into(), ("light samples", 0)),
            AppCommand::Inspect(Inspect::SetBtfScheme(_)) => ("BTF interpolation".into(), ("btf scheme", 0)),
            AppCommand::Inspect(Inspect::SetEnvironmentRotation(_)) => {
                ("environment rotation".into(), ("environment rotation", 0))
            }
            AppCommand::SetEnvironmentIntensity(_) => ("environment intensity".into(), ("environment intensity", 0)),
            AppCommand::SetEnvironmentBackground(v) => {
                (format!("{} the map behind", if *v { "show" } else { "hide" }), ("environment background", 0))
            }
            _ => return None,
        })
    }

    /// Goes back (`undo`) or forward one step.
    fn step_history(&mut self, undo: bool, ch: &mut Changes) {
        let now = self.doc.state();
        let label = if undo { self.history.undo_label() } else { self.history.redo_label() }.map(String::from);
        let back = if undo { self.history.undo(now.clone()) } else { self.history.redo(now.clone()) };
        let (Some(state), Some(label)) = (back, label) else { return };
        if state.geometry_differs(&now) {
            ch.geometry = true;
        } else {
            ch.shading = true;
        }
        self.doc.restore(state);
        self.status = format!("{} {label}", if undo { "undid" } else { "redid" });
    }

    /// Does what drops the document's edits, or asks first if some are not saved. A new
    /// environment map is an edit, not a new document.
    pub fn drop_edits(&mut self, p: Pending) {
        let env = matches!(&p, Pending::Open(f) if import::FileKind::of(f).is_environment());
        if self.history.is_modified() && !env {
            self.prompt = Some(p);
        } else {
            self.proceed(p);
        }
    }

    fn proceed(&mut self, p: Pending) {
        match p {
            Pending::Open(p) => self.open(p),
            Pending::DefaultScene => self.default_scene(),
            Pending::Reopen => {
                if let Some(p) = self.doc.path.clone().filter(|p| import::FileKind::of(p).is_exchange()) {
                    self.open(p);
                }
            }
            Pending::Quit => self.quitting = true,
        }
    }

    fn answer(&mut self, a: Answer) {
        let Some(p) = self.prompt.take() else { return };
        match a {
            Answer::Discard => self.proceed(p),
            Answer::Cancel => self.status = "the edits stay".into(),
            Answer::Save => match self.doc.save_path().map(PathBuf::from) {
                Some(to) => {
                    if self.save_to(to) {
                        self.proceed(p);
                    }
                }
                None => {
                    self.after_save = Some(p);
                    self.start_dialog(DialogKind::SaveScene);
                }
            },
        }
    }

    fn start_dialog(&mut self, kind: DialogKind) {
        let dir = match kind {
            DialogKind::SaveScene => self.doc.save_path().or(self.doc.path.as_deref()).and_then(|p| p.parent()),
            _ => self.settings.recent.first().and_then(|p| p.parent()),
        };
        match Dialog::start(kind, dir.map(PathBuf::from)) {
            Some(d) => self.dialog = Some(d),
            None => self.browse(kind),
        }
    }

    /// Saves the document as a scene file at `to` (seen by the camera now); false if it could
    /// not be written (the status says why).
    pub fn save_to(&mut self, to: PathBuf) -> bool {
        let opts = self.settings.load_options();
        let bicubic = (opts.conversion == import::iges::Conversion::Bicubic).then_some(opts.tolerance);
        let view = (self.settings.exposure_ev as f64, self.settings.tone.name());
        match self.doc.save(&to, self.camera, bicubic, view) {
            Ok(()) => {
                self.history.mark_saved();
                self.settings.add_recent(&to);
                self.status = format!("saved {}", to.display());
                self.doc.saved_as = Some(to);
                true
            }
            Err(e) => {
                self.status = format!("not saved: {e}");
                self.notify(super::notify::Level::Error, self.status.clone(), false);
                false
            }
        }
    }

    fn apply_other(&mut self, c: AppCommand, ch: &mut Changes) {
        match c {
            AppCommand::Open(p) => self.drop_edits(Pending::Open(p)),
            AppCommand::Dialog(kind) => self.start_dialog(kind),
            AppCommand::Browse(kind) => self.browse(kind),
            AppCommand::Chosen(kind, p) => self.chosen(kind, p),
            AppCommand::DefaultScene => self.drop_edits(Pending::DefaultScene),
            AppCommand::CancelJob => self.cancel_job(),
            AppCommand::Reopen => self.drop_edits(Pending::Reopen),
            AppCommand::Undo => self.step_history(true, ch),
            AppCommand::Redo => self.step_history(false, ch),
            AppCommand::Save => match self.doc.save_path().map(PathBuf::from) {
                Some(to) => {
                    self.save_to(to);
                }
                None => self.start_dialog(DialogKind::SaveScene),
            },
            AppCommand::SaveAs => self.start_dialog(DialogKind::SaveScene),
            AppCommand::Quit => self.drop_edits(Pending::Quit),
            AppCommand::Answer(a) => self.answer(a),
            AppCommand::Gizmo(m) => self.gizmo_state.mode = m,
            AppCommand::SelectPart(k) => self.selected_part = k.filter(|&k| k < self.doc.parts.len()),
            AppCommand::SetPartVisible(k, v) => {
                if let Some(p) = self.doc.parts.get_mut(k) {
                    p.visible = v;
                    ch.geometry = true;
                }
            }
            AppCommand::PlacePart { part, rotate, translate } => {
                if let Some(p) = self.doc.parts.get_mut(part)
                    && rotate.is_finite()
                    && translate.is_finite()
                {
                    (p.rotate, p.translate) = (rotate, translate);
                    ch.geometry = true;
                }
            }
            AppCommand::SetPartMaterial(k, m) => {
                if let Some(p) = self.doc.parts.get_mut(k) {
                    p.material = m.filter(|&m| (m as usize) < self.doc.materials.len());
                    ch.shading = true;
                }
            }
            AppCommand::SetVariant(v) => {
                self.doc.set_variant(v);
                ch.shading = true;
            }
            AppCommand::SetMaterial(i, m) => {
                if let Some(slot) = self.doc.materials.get_mut(i) {
                    *slot = m;
                    ch.shading = true;
                }
            }
            AppCommand::SetLight(i, l) => {
                if let Some(slot) = self.doc.lights.get_mut(i) {
                    *slot = l;
                    ch.shading = true;
                }
            }
            AppCommand::SetClipPlanes(planes) => {
                self.doc.clip_planes = planes;
                ch.shading = true;
            }
            AppCommand::Inspect(c) => self.inspect(c, ch),
            AppCommand::SetCamera(cam) => self.set_camera(cam),
            c @ (AppCommand::GoToBookmark(_)
            | AppCommand::AddBookmark(_)
            | AppCommand::DeleteBookmark(_)
            | AppCommand::Turntable(_)
            | AppCommand::Present(_)) => self.apply_presenter(c),
            AppCommand::RenderStill => self.open_still_form(),
            AppCommand::FrameAll => self.frame_all(),
            AppCommand::FrameContinuityEdge(k) => {
                if let Some(cam) = self.frame_edge(k) {
                    self.continuity.selected = Some(k);
                    self.set_camera(cam);
                }
            }
            AppCommand::FrameSelection => self.frame_selection(),
            AppCommand::SceneCamera => {
                self.set_camera(renderer::render::scene_camera_in(&self.doc.base, self.aspect()))
            }
            AppCommand::View(v) => self.set_camera(v.camera(&self.camera, &self.trace.bounds, self.aspect())),
            AppCommand::Pick { x, y } => self.pick_pixel(x, y),
            AppCommand::SideTab(t) => {
                self.side_tab = t;
                self.settings.show_side_panel = true;
            }
            AppCommand::RestartSession => {
                // The old session stops as it drops.
                self.session = None;
                self.start_session();
                self.film.invalidate();
            }
            AppCommand::SessionSettings => {
                let s = self.session_settings();
                self.send(|x| x.set_settings(s));
            }
            AppCommand::SetAnalysis(a) => {
                self.analysis = a;
                ch.shading = true;
                let s = self.session_settings();
                self.send(|x| x.set_settings(s));
                self.film.invalidate();
            }
            AppCommand::RemapFilm => self.film.invalidate(),
            AppCommand::SetEnvironmentIntensity(k) => {
                if let Some(env) = &mut self.doc.environment
                    && k.is_finite()
                    && k >= 0.0
                {
                    let mut m = (*env.map).clone();
                    m.intensity = k;
                    env.map = Arc::new(m);
                    ch.shading = true;
                }
            }
            AppCommand::SetEnvironmentBackground(v) => {
                if let Some(env) = &mut self.doc.environment {
                    env.visible = v;
                    ch.shading = true;
                }
            }
            AppCommand::ResetView => {
                (self.settings.exposure_ev, self.settings.tone) = (0.0, super::Tone::Auto);
                self.film.invalidate();
            }
        }
    }

    /// What an inspector asked for.
    fn inspect(&mut self, c: Inspect, ch: &mut Changes) {
        match c {
            Inspect::SelectPatch(None) => self.pick = None,
            Inspect::SelectPatch(Some(p)) => self.selected_part = self.doc.part_of_composed_patch(p),
            Inspect::SelectSurface(s) => self.trim_view.surface = s,
            Inspect::ShowControlNet(b) => self.patch_inspector.show_control_net = b,
            Inspect::ShowSubPatches(b) => self.patch_inspector.show_subpatches = b,
            Inspect::SetLightSamples { k, .. } => {
                if let Some(env) = &mut self.doc.environment {
                    env.samples = k.max(1);
                    ch.shading = true;
                }
            }
            Inspect::SetBtfScheme(scheme) => {
                let btf = self.btf_index.min(self.scene.shading.btfs.len().saturating_sub(1)) as u32;
                let n = self.doc.set_btf_scheme(btf, scheme);
                self.status = format!("{} of BTF {btf} shaded with {}", super::count(n, "material"), scheme.name());
                ch.shading |= n > 0;
            }
            Inspect::SetEnvironmentRotation(r) => {
                if let Some(env) = &mut self.doc.environment {
                    let mut m = (*env.map).clone();
                    m.rotation = r;
                    env.map = Arc::new(m);
                    ch.shading = true;
                }
            }
        }
    }
}
