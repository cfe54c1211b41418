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
use super::viewport::View;
use super::{SideTab, Workbench};

#[derive(Clone, Debug, PartialEq)]
pub enum AppCommand {
    /// Open a model, scene or environment map.
    Open(PathBuf),
    /// Ask for a file.
    Dialog(DialogKind),
    /// Back to the built-in scene.
    DefaultScene,
    CancelJob,
    /// The IGES model on show again, with the conversion now set.
    Reopen,
    SelectPart(Option<usize>),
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
    SetLight(usize, Light),
    SetClipPlanes(Vec<ClipPlane>),
    Inspect(Inspect),
    SetCamera(Camera),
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

    fn apply_one(&mut self, c: AppCommand, ch: &mut Changes) {
        match c {
            AppCommand::Open(p) => self.open(p),
            AppCommand::Dialog(kind) => {
                let dir = self.settings.recent.first().and_then(|p| p.parent()).map(PathBuf::from);
                match Dialog::start(kind, dir) {
                    Some(d) => self.dialog = Some(d),
                    None => self.status = "cannot start the file dialog".into(),
                }
            }
            AppCommand::DefaultScene => self.default_scene(),
            AppCommand::CancelJob => self.cancel_job(),
            AppCommand::Reopen => {
                if let Some(p) = self.doc.path.clone().filter(|p| import::FileKind::of(p) == import::FileKind::Iges) {
                    self.open(p);
                }
            }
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
            AppCommand::FrameAll => self.frame_all(),
            AppCommand::FrameSelection => self.frame_selection(),
            AppCommand::SceneCamera => {
                self.set_camera(renderer::render::scene_camera_in(&self.doc.base, self.aspect()))
            }
            AppCommand::View(v) => self.set_camera(v.camera(&self.camera, &self.trace.bounds, self.aspect())),
            AppCommand::Pick { x, y } => self.pick_pixel(x, y),
            AppCommand::SideTab(t) => self.side_tab = t,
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
            AppCommand::RemapFilm => self.film.invalidate(),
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
                self.status = format!("{n} material(s) of BTF {btf} shaded with {}", scheme.name());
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
