//! The workbench window: `freeform` with no arguments, or `freeform gui [FILE]`.
//!
//! The UI owns a [`RenderSession`] and only ever sends it commands and copies its film: a
//! camera move is `set_camera`, a material or cutting-plane edit a new `Scene` with the same
//! `TraceScene`, a geometry edit (hiding or moving a part) a `TraceScene` built on a job
//! thread ([`jobs`]). The film is tone mapped and uploaded only when the session has new
//! tiles, at most about 30 times a second.
//!
//! Panels, menus, inspectors and the viewport return [`AppCommand`]s, which
//! [`Workbench::apply`] carries out once a frame ([`command`]).
//!
//! - [`doc`]: the loaded scene and the user's changes on top of it; [`history`]: undo, redo
//!   and whether the edits are saved.
//! - [`command`]: what the UI asks for, and the one place that does it.
//! - [`menu`], [`status_bar`], [`side_panel`], [`panels`] (the scene and material panels),
//!   [`viewport`] (camera controls and the film texture), [`gizmo`] (moving and turning the
//!   selected part in the viewport): what is drawn.
//! - [`dialogs`]: file dialogs on their own threads; [`browser`]: the built-in one, where
//!   they show none; [`notify`]: toasts.
//! - [`jobs`]: import and build off the UI thread, with cancel; [`continuity`]: the
//!   continuity check's window, run off the UI thread, and its edges over the viewport.
//! - [`settings`]: what persists between runs; [`app`]: the eframe window around it all.

pub mod app;
pub mod browser;
pub mod command;
pub mod continuity;
pub mod dialogs;
pub mod doc;
pub mod gizmo;
pub mod history;
pub mod jobs;
pub mod menu;
pub mod notify;
pub mod panels;
pub mod present;
pub mod settings;
pub mod side_panel;
pub mod status_bar;
pub mod still;
pub mod viewport;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use egui::{Key, Ui};
use inspectors::btf_sphere::BtfSphere;
use inspectors::light_samples::LightSampleView;
use inspectors::patch::{PatchInspector, Pick};
use inspectors::trim_view::TrimView;
use renderer::camera::Camera;
use renderer::render::scene_camera_in;
use renderer::scene::{Scene, clip_ray};
use renderer::session::{RenderSession, SessionConfig, SessionSettings};
use renderer::trace_scene::{GeometrySettings, TraceScene};

pub use self::app::{App, run};
use self::browser::FileBrowser;
pub use self::command::{Answer, AppCommand, Pending};
use self::dialogs::Dialog;
use self::doc::Document;
use self::history::History;
use self::jobs::{Job, Output};
use self::notify::{Level, Toasts};
pub use self::settings::{Settings, Tone};
use self::viewport::FilmTexture;

/// Which tab the right-hand panel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SideTab {
    Materials,
    Inspector,
    LightSamples,
    Btf,
    /// The environment map: file, rotation, intensity.
    Environment,
    /// Every message of the session and the warnings of the scene's import, in full.
    Messages,
    /// Camera bookmarks, the turntable and presentation mode.
    Views,
}

/// The whole workbench state, independent of eframe (the tests drive it through egui_kittest).
pub struct Workbench {
    pub settings: Settings,
    pub doc: Document,
    /// What the session renders now.
    pub scene: Arc<Scene>,
    pub trace: Arc<TraceScene>,
    pub camera: Camera,
    pub session: Option<RenderSession>,
    /// Film size the session renders at.
    pub film_size: [u32; 2],
    pub job: Option<Job>,
    /// A geometry edit arrived while a job ran: build again when it ends.
    rebuild_pending: bool,
    pub status: String,
    pub selected_part: Option<usize>,
    /// The move/rotate gizmo on the selected part: its mode and the drag on it.
    pub gizmo_state: gizmo::GizmoState,
    pub pick: Option<Pick>,
    pub patch_inspector: PatchInspector,
    pub trim_view: TrimView,
    pub light_view: LightSampleView,
    pub btf_view: BtfSphere,
    /// The BTF the BTF tab shows.
    pub btf_index: usize,
    pub side_tab: SideTab,
    pub film: FilmTexture,
    /// The surface analysis shown in place of the lit image (View > Analysis, F6), as set:
    /// resolved for the view whenever the shading or the camera goes to the session.
    pub analysis: Option<renderer::analysis::Analysis>,
    /// View > Continuity check: its tolerances, the check running or done, the edge picked.
    pub continuity: continuity::ContinuityPanel,
    /// Scenes sent to the session (for the status line and the tests).
    pub scenes_sent: u64,
    pub screenshot: Option<PathBuf>,
    dialog: Option<Dialog>,
    /// The built-in file browser, while it is open.
    pub browser: Option<FileBrowser>,
    pub toasts: Toasts,
    last_upload: Instant,
    last_frame: Instant,
    /// Smoothed UI frames per second.
    pub ui_fps: f32,
    /// Where the viewport was drawn last frame.
    pub viewport_rect: egui::Rect,
    /// Milliseconds the last frame spent in [`Workbench::ui`] (smoothed), the film upload included.
    pub ui_ms: f32,
    /// Set for the file named on the command line: if it cannot be opened, the window closes
    /// and `freeform gui` exits with the error ([`Workbench::failed_to_start`]).
    pub exit_if_open_fails: bool,
    /// Why the command line's file could not be opened.
    pub failed_to_start: Option<String>,
    /// The status message as last drawn and when it changed (messages expire).
    status_shown: (String, Instant),
    /// Every status message so far, oldest first (the newest 500), with its time.
    pub messages: Vec<(std::time::SystemTime, String)>,
    /// The stages of the last file opened, each with its start in seconds.
    pub load_stages: Vec<(f64, String)>,
    /// For (selected part, scenes sent): whether each patch of the scene on show is selected.
    pub highlight: ((Option<usize>, u64), Vec<bool>),
    pub history: History,
    /// What waits for the unsaved-edits prompt's answer.
    pub prompt: Option<Pending>,
    /// What goes on once the Save-as dialog has saved.
    after_save: Option<Pending>,
    /// A pointer button is down this frame (edits of one field coalesce).
    pointer_down: bool,
    /// The window closes (asked for, and the edits saved or dropped).
    pub quitting: bool,
    /// The window title as last set.
    title_shown: String,
    /// A popup (a colour picker, a combo box) was open when the pointer last went down: the
    /// click in the viewport that closes it picks nothing.
    popup_was_open: bool,
    /// A popup was drawn in the last frame.
    popup_last_frame: bool,
    /// The camera's generation as last sent and when; a newer camera waits for that frame
    /// ([`Workbench::send_held_camera`]).
    camera_sent: (u64, Instant),
    camera_held: bool,
    /// Bookmarks, transitions, the turntable and presentation mode.
    pub present: present::Presenter,
    /// File > Render still...: the form while it is open, the still while it renders.
    pub still_form: Option<still::StillForm>,
    pub still: Option<still::Still>,
}

impl Workbench {
    /// The workbench on the built-in default scene; `open` starts loading a file at once.
    pub fn new(settings: Settings, open: Option<PathBuf>) -> Workbench {
        let scene = import::default_scene();
        let trace = TraceScene::build(&scene, &GeometrySettings::default());
        let camera = scene_camera_in(&scene, 320.0 / 240.0);
        let mut wb = Workbench {
            settings,
            doc: Document::new(scene.clone(), None, Vec::new()),
            scene: Arc::new(scene),
            trace: Arc::new(trace),
            camera,
            session: None,
            film_size: [320, 240], // (the camera above is for it)
            job: None,
            rebuild_pending: false,
            status: "default scene: open a file (File > Open) or drop one on the window".into(),
            selected_part: None,
            gizmo_state: gizmo::GizmoState::default(),
            pick: None,
            patch_inspector: PatchInspector::default(),
            trim_view: TrimView::default(),
            light_view: LightSampleView::default(),
            btf_view: BtfSphere::default(),
            btf_index: 0,
            side_tab: SideTab::Materials,
            film: FilmTexture::default(),
            analysis: None,
            continuity: continuity::ContinuityPanel::default(),
            scenes_sent: 0,
            screenshot: None,
            dialog: None,
            browser: None,
            toasts: Toasts::default(),
            last_upload: Instant::now(),
            last_frame: Instant::now(),
            ui_fps: 0.0,
            viewport_rect: egui::Rect::NOTHING,
            ui_ms: 0.0,
            exit_if_open_fails: false,
            failed_to_start: None,
            status_shown: (String::new(), Instant::now()),
            messages: Vec::new(),
            load_stages: Vec::new(),
            highlight: ((None, u64::MAX), Vec::new()),
            history: History::default(),
            prompt: None,
            after_save: None,
            pointer_down: false,
            quitting: false,
            title_shown: String::new(),
            popup_was_open: false,
            popup_last_frame: false,
            camera_sent: (0, Instant::now()),
            camera_held: false,
            present: present::Presenter::default(),
            still_form: None,
            still: None,
        };
        wb.start_session();
        if let Some(p) = open {
            wb.open(p);
        }
        wb
    }

    /// What the render session is asked for (a settings file's unusable values fall back to
    /// the defaults).
    pub fn session_settings(&self) -> SessionSettings {
        let [w, h] = self.film_size;
        let b = self.settings.interleave;
        SessionSettings {
            samples_per_pass: 1,
            preview: true,
            interleave: if renderer::interleave::valid_block(b) { b } else { 0 },
            edge_rays: self.settings.edge_rays.clamp(1, renderer::interleave::MAX_EDGE_RAYS),
            // An analysis is shown by the direct mode's camera rays.
            integrator: if self.analysis.is_some() {
                renderer::integrator::Integrator::Direct
            } else {
                self.settings.integrator
            },
            ..SessionSettings::new(w, h, self.settings.samples_per_pixel)
        }
    }

    /// The render threads the settings ask for.
    pub fn render_threads(&self) -> usize {
        match self.settings.render_threads {
            0 => rayon::current_num_threads(),
            n => n,
        }
    }

    fn start_session(&mut self) {
        let config = SessionConfig {
            local_threads: self.render_threads(),
            target_frame_time: self.settings.frame_time(),
            ..SessionConfig::default()
        };
        let s = self.session_settings();
        match RenderSession::start(self.scene.clone(), self.trace.clone(), self.camera, s, config) {
            Ok(session) => self.session = Some(session),
            Err(e) => self.status = format!("cannot start rendering: {e}"),
        }
    }

    fn send(&mut self, f: impl FnOnce(&RenderSession) -> Result<u64, renderer::session::SessionError>) {
        if let Some(s) = &self.session
            && let Err(e) = f(s)
        {
            self.status = format!("renderer: {e}");
        }
    }

    /// Opens a model, scene or environment map in the background.
    pub fn open(&mut self, path: PathBuf) {
        if let Some(j) = &self.job {
            j.cancel();
        }
        // Another file asked for: the command line's no longer decides the exit.
        self.exit_if_open_fails = false;
        self.rebuild_pending = false;
        self.status = format!("opening {}", path.display());
        self.job = Some(if import::FileKind::of(&path).is_environment() {
            Job::environment(path, self.settings.environment_samples)
        } else {
            Job::open(path, self.settings.load_options())
        });
    }

    pub fn cancel_job(&mut self) {
        if let Some(j) = self.job.take() {
            j.cancel();
            self.status = format!("cancelled: {}", j.label);
        }
        self.rebuild_pending = false;
    }

    /// Back to the built-in default scene.
    pub fn default_scene(&mut self) {
        self.cancel_job();
        let scene = import::default_scene();
        let trace = TraceScene::build(&scene, &GeometrySettings::default());
        self.doc = Document::new(scene, None, Vec::new());
        (self.settings.exposure_ev, self.settings.tone) = self.doc.view;
        self.film.invalidate();
        self.history = History::default();
        self.camera = scene_camera_in(&self.doc.base, self.aspect());
        self.selected_part = None;
        let cam = self.camera;
        self.set_scene(Arc::new(self.doc.compose()), Arc::new(trace));
        self.send(|s| s.set_camera(cam));
    }

    /// Takes a finished job's result.
    pub fn poll_job(&mut self) {
        let Some(result) = self.job.as_ref().and_then(Job::poll) else { return };
        let Some(job) = self.job.take() else { return };
        let (label, stages) = (job.label, job.progress.seen());
        if !stages.is_empty() {
            self.load_stages = stages;
        }
        let first = std::mem::take(&mut self.exit_if_open_fails);
        match result {
            Err(e) if first => self.failed_to_start = Some(format!("{label} failed: {e}")),
            Err(e) => {
                // The scene on show stays; the toast says why, in full.
                self.status = format!("{label} failed: {e}");
                self.notify(Level::Error, self.status.clone(), false);
            }
            Ok(Output::Opened { doc, trace }) => {
                let path = doc.path.clone().unwrap_or_default();
                self.settings.add_recent(&path);
                let (warnings, scene) = (&doc.warnings, &doc.base);
                let n = warnings.len();
                self.status = format!(
                    "{}: {}, {}, {}{}",
                    path.display(),
                    count(scene.patches.len(), "patch"),
                    count(scene.triangles.len(), "triangle"),
                    count(scene.parts.len().max(1), "part"),
                    if n == 0 { String::new() } else { format!("; {} (see the scene panel)", count(n, "warning")) }
                );
                if let Some(w) = warnings.first() {
                    self.status.push_str(&format!("; {w}"));
                    let more = if n > 1 { format!(" (and {} more)", n - 1) } else { String::new() };
                    let text = format!("{}: {w}{more}", path.display());
                    self.notify(Level::Warning, text, true);
                }
                self.doc = *doc;
                // The scene's own exposure and tone mapping (none: the defaults), not the last file's.
                (self.settings.exposure_ev, self.settings.tone) = self.doc.view;
                self.film.invalidate();
                self.history = History::default();
                self.camera = scene_camera_in(&self.doc.base, self.aspect());
                self.selected_part = None;
                self.pick = None;
                self.trim_view = TrimView::default();
                let scene = Arc::new(self.doc.compose());
                self.set_scene(scene, Arc::new(trace));
                let cam = self.camera;
                self.send(|s| s.set_camera(cam));
            }
            Ok(Output::Environment { path, env, warnings }) => {
                self.settings.add_recent(&path);
                self.status = format!("{}: environment map, {}x{}", path.display(), env.map.width, env.map.height);
                if let Some(w) = warnings.first() {
                    self.status.push_str(&format!("; {w}"));
                    self.notify(Level::Warning, format!("{}: {w}", path.display()), true);
                }
                let before = self.doc.state();
                let name = path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
                (self.doc.environment, self.doc.environment_file) = (Some(env), Some(path));
                self.history.record(format!("environment map {name}"), ("environment map", 0), before, false);
                self.shading_changed();
            }
            Ok(Output::Rebuilt { mut scene, trace }) => {
                // Shading as it is now: edits made while the job ran are kept.
                self.doc.shade(&mut scene);
                self.set_scene(Arc::new(*scene), Arc::new(trace));
                let (np, nt) = (self.scene.patches.len(), self.scene.triangles.len());
                self.status = format!("{}, {} in view", count(np, "patch"), count(nt, "triangle"));
            }
        }
        // The log on stderr: what was opened or went wrong (the smoke test waits for it).
        eprintln!("freeform: {}", self.status);
        if self.rebuild_pending {
            self.rebuild_pending = false;
            self.geometry_changed();
        }
    }

    /// The scene on show stops rendering while a model or scene file loads (the load wants the
    /// cores), and goes on once the load ends, fails or is cancelled.
    fn pause_while_loading(&self) {
        // A still being rendered has the cores too.
        let loading = self.job.as_ref().is_some_and(|j| j.loads) || self.still.is_some();
        if let Some(s) = &self.session
            && s.is_paused() != loading
        {
            s.pause(loading);
        }
    }

    fn set_scene(&mut self, scene: Arc<Scene>, trace: Arc<TraceScene>) {
        self.scene = scene.clone();
        self.trace = trace.clone();
        self.pick = None;
        self.scenes_sent += 1;
        self.send(|s| s.set_scene(scene, trace));
    }

    /// Materials, variant, lights or cutting planes changed: same geometry, new scene.
    pub fn shading_changed(&mut self) {
        // The geometry is shared, not copied.
        let mut s = (*self.scene).clone();
        self.doc.shade(&mut s);
        s.shading.analysis = self.resolved_analysis(&self.camera);
        let shading = Arc::new(s.shading.clone());
        self.scene = Arc::new(s);
        self.pick = None;
        self.scenes_sent += 1;
        self.send(|x| x.set_shading(shading));
    }

    /// Visibility or placement changed: build the `TraceScene` again off the UI thread.
    pub fn geometry_changed(&mut self) {
        if self.job.is_some() {
            self.rebuild_pending = true;
            return;
        }
        let scene = self.doc.compose();
        if scene.patches.is_empty() && scene.triangles.is_empty() {
            // Nothing to trace: show the background alone.
            self.status = "every part is hidden".into();
        }
        self.job = Some(Job::rebuild(scene));
    }

    /// The view moves to `cam`. While it keeps moving, a camera goes to the session once the
    /// frame of the last one is whole on show (its preview landed), so every frame shown is
    /// one view rather than tiles of several; the newest camera waits, at most two frame
    /// times.
    pub fn set_camera(&mut self, cam: Camera) {
        if cam != self.camera && cam.eye.is_finite() && cam.target.is_finite() && cam.eye != cam.target {
            self.camera = cam;
            self.camera_held = true;
            self.send_held_camera();
        }
    }

    /// The analysis set, resolved for `cam` and the film (the zebra's bars following the
    /// camera, the isoparms' pixel, an automatic curvature range from what is in view).
    pub fn resolved_analysis(&self, cam: &Camera) -> Option<renderer::analysis::Analysis> {
        let [w, h] = self.film_size;
        self.analysis.map(|a| a.resolve(&self.trace, cam, w, h))
    }

    /// Sends the camera waiting in [`Workbench::set_camera`] if the last one's frame is in.
    fn send_held_camera(&mut self) {
        // An analysis that depends on the view goes with the camera (same geometry).
        let shading = self.camera_held.then(|| self.resolved_analysis(&self.camera)).flatten().map(|a| {
            let mut sh = self.scene.shading.clone();
            sh.analysis = Some(a);
            sh
        });
        let Some(session) = self.camera_held.then_some(()).and(self.session.as_ref()) else { return };
        let (g, at) = self.camera_sent;
        let st = session.stats();
        let landed = st.generation > g || (st.generation == g && (st.preview_seconds.is_some() || st.converged));
        let late = at.elapsed() > 2 * self.settings.frame_time();
        if landed || late || st.paused || st.preview_stride.is_none() && st.generation == g {
            let cam = self.camera;
            if let Some(sh) = shading {
                let sh = Arc::new(sh);
                let _ = session.set_shading(sh.clone());
                self.scene = Arc::new(Scene { shading: (*sh).clone(), ..(*self.scene).clone() });
            }
            match session.set_camera(cam) {
                Ok(g) => self.camera_sent = (g, Instant::now()),
                Err(e) => self.status = format!("renderer: {e}"),
            }
            self.camera_held = false;
        }
    }

    /// The film's width over its height.
    pub fn aspect(&self) -> f64 {
        self.film_size[0].max(1) as f64 / self.film_size[1].max(1) as f64
    }

    pub fn frame_all(&mut self) {
        let cam = viewport::frame_all(&self.camera, &self.trace.bounds, self.aspect());
        self.set_camera(cam);
    }

    /// Frames the selected part (all, without a selection), looking the way the camera looks.
    pub fn frame_selection(&mut self) {
        let b = match self.selected_part.and_then(|k| self.doc.parts.get(k)) {
            Some(p) => p.bounds(&self.doc.base),
            None => self.trace.bounds,
        };
        let cam = viewport::frame_all(&self.camera, &b, self.aspect());
        self.set_camera(cam);
    }

    /// Casts the camera ray through film pixel `(x, y)` and inspects what it hits.
    pub fn pick_pixel(&mut self, x: f64, y: f64) {
        let [w, h] = self.film_size;
        // The light-sample view showing the renderer's draw follows the picked pixel.
        let light_draw = self.side_tab == SideTab::LightSamples && self.light_view.draw.is_some();
        if let Some(d) = &mut self.light_view.draw {
            (d.x, d.y) = (x.clamp(0.0, (w.max(1) - 1) as f64) as u32, y.clamp(0.0, (h.max(1) - 1) as f64) as u32);
        }
        let ray = clip_ray(&self.scene.shading.clip_planes, self.camera.frame(w, h).ray(x, y));
        match self.trace.intersect(&ray) {
            Some(hit) => {
                let mut p = Pick::new(&hit, &self.trace, &self.scene);
                // Measuring: the last pick stays as the other end (one level deep).
                p.previous = self.pick.take().map(|mut q| {
                    q.previous = None;
                    Box::new(q)
                });
                if let renderer::trace_scene::HitKind::Patch { patch, .. } = hit.kind {
                    self.selected_part = self.doc.part_of_composed_patch(patch);
                    self.status = format!("picked patch {patch} at t = {:.6}", hit.t);
                } else {
                    self.status = format!("picked a triangle at t = {:.6}", hit.t);
                }
                self.pick = Some(p);
                if !light_draw {
                    self.side_tab = SideTab::Inspector;
                }
            }
            None => {
                self.pick = None;
                self.status = "nothing there".into();
            }
        }
        log(&self.status);
    }

    fn poll_dialog(&mut self) {
        let Some((kind, chosen)) = self.dialog.as_ref().and_then(Dialog::poll) else { return };
        let not_shown = self.dialog.take().is_some_and(|d| d.was_not_shown());
        if chosen.is_none() && not_shown {
            // No dialog on this system (no desktop portal or zenity): the built-in one.
            self.browse(kind);
            self.status = "no file dialog on this system: the built-in file browser".into();
        } else {
            self.chosen(kind, chosen);
        }
    }

    /// Writes the converged image to `path` (.png tone mapped, .exr linear) once it converges.
    pub fn request_screenshot(&mut self, path: PathBuf) {
        self.status = format!("screenshot {} waits for the image to converge", path.display());
        self.screenshot = Some(path);
    }

    fn take_screenshot_if_converged(&mut self) {
        let Some(session) = &self.session else { return };
        if self.screenshot.is_none() || !session.stats().converged {
            return;
        }
        let Some(path) = self.screenshot.take() else { return };
        let film = session.film();
        let tone = self.tone_shown();
        self.status = match crate::output::write_image(&film.to_film(), &path, &tone) {
            Ok(()) => {
                format!("wrote {} ({}x{}, {} spp)", path.display(), film.width, film.height, film.samples_per_pixel)
            }
            Err(e) => {
                self.notify(Level::Error, format!("{e:#}"), false);
                format!("{e:#}")
            }
        };
        log(&self.status);
    }

    /// Copies and uploads the film when the session has new tiles (at most ~30 times a second
    /// while it renders).
    fn update_film(&mut self, ctx: &egui::Context) -> bool {
        // The selected part's patches, marked by the composed scene's patch index.
        let want = (self.selected_part, self.scenes_sent);
        if self.highlight.0 != want {
            let parts = match self.selected_part {
                Some(k) => self.doc.composed_patch_parts().into_iter().map(|o| o as usize == k).collect(),
                None => Vec::new(),
            };
            self.highlight = (want, parts);
            self.film.invalidate();
        }
        let Some(session) = &self.session else { return false };
        let st = session.stats();
        let key = (st.generation, st.samples_per_pixel, st.tiles_done);
        let due = self.last_upload.elapsed() >= Duration::from_millis(33) || st.converged;
        if self.film.is_stale(key) && (due || self.film.texture.is_none()) {
            let film = session.film();
            let tone = self.tone_shown();
            let planes = &self.scene.shading.clip_planes;
            self.film.upload(ctx, &film, &tone, key, &self.highlight.1, &self.camera, planes, st.preview_stride);
            self.last_upload = Instant::now();
        }
        !st.converged
    }

    /// The tone mapping of the film on show: an analysis shows its colours as they are.
    pub fn tone_shown(&self) -> renderer::tonemap::ToneMap {
        if self.scene.shading.analysis.is_some() {
            use renderer::tonemap::{Operator, ToneMap};
            ToneMap { operator: Operator::Linear, exposure_ev: 0.0, auto_exposure: false }
        } else {
            self.settings.tone_map(self.scene.shading.environment.is_some())
        }
    }

    /// The document's name, with a `*` while it has unsaved edits.
    pub fn title(&self) -> String {
        format!("{}{}", self.doc.title(), if self.history.is_modified() { "*" } else { "" })
    }

    /// Ctrl+Z, Ctrl+Shift+Z or Ctrl+Y, Ctrl+S, Ctrl+Q (not while a text field has the keys).
    fn shortcuts(&self, ctx: &egui::Context) -> Vec<AppCommand> {
        use egui::{KeyboardShortcut as K, Modifiers as M};
        // The prompt waits for its answer; a text field keeps its own keys.
        if self.prompt.is_some() || self.browser.is_some() || ctx.egui_wants_keyboard_input() {
            return Vec::new();
        }
        ctx.input_mut(|i| {
            // Shift+Z first: the plain shortcut would take it too.
            let keys = [
                (K::new(M::COMMAND | M::SHIFT, Key::Z), AppCommand::Redo),
                (K::new(M::COMMAND, Key::Y), AppCommand::Redo),
                (K::new(M::COMMAND, Key::Z), AppCommand::Undo),
                (K::new(M::COMMAND, Key::S), AppCommand::Save),
                (K::new(M::COMMAND, Key::Q), AppCommand::Quit),
                (K::new(M::NONE, Key::F6), AppCommand::SetAnalysis(next_analysis(self.analysis))),
            ];
            keys.into_iter().filter(|(k, _)| i.consume_shortcut(k)).map(|(_, c)| c).collect()
        })
    }

    /// The modal asking whether to save edits that would be dropped.
    fn unsaved_prompt(&self, ctx: &egui::Context) -> Vec<AppCommand> {
        let Some(p) = &self.prompt else { return Vec::new() };
        let what = match p {
            Pending::Open(f) => format!("Opening {}", f.display()),
            Pending::DefaultScene => "The default scene".into(),
            Pending::Reopen => "Opening the model again".into(),
            Pending::Quit => "Quitting".into(),
        };
        let mut out = Vec::new();
        let modal = egui::Modal::new(egui::Id::unique("unsaved-edits")).show(ctx, |ui| {
            ui.heading("Unsaved edits");
            ui.label(format!("{what} drops the edits of {}. Save them first?", self.doc.title()));
            ui.horizontal(|ui| {
                for (label, a) in [("Save", Answer::Save), ("Discard", Answer::Discard), ("Cancel", Answer::Cancel)] {
                    if ui.button(label).clicked() {
                        out.push(AppCommand::Answer(a));
                    }
                }
            });
        });
        if out.is_empty() && modal.should_close() {
            out.push(AppCommand::Answer(Answer::Cancel));
        }
        out
    }

    /// Draws the whole workbench.
    pub fn ui(&mut self, ui: &mut Ui) {
        let ctx = ui.ctx().clone();
        let now = Instant::now();
        let dt = now.duration_since(self.last_frame).as_secs_f32().clamp(1e-4, 0.25);
        self.last_frame = now;
        self.ui_fps = if self.ui_fps == 0.0 { 1.0 / dt } else { 0.9 * self.ui_fps + 0.1 / dt };
        if ctx.input(|i| i.pointer.any_pressed()) {
            self.popup_was_open = self.popup_last_frame;
        }
        self.poll_job();
        self.poll_continuity(&ctx);
        self.pause_while_loading();
        self.poll_dialog();
        self.pointer_down = ctx.input(|i| i.pointer.any_down());
        if !self.pointer_down {
            self.history.close();
        }
        let dropped: Vec<PathBuf> = ctx.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
        let mut commands: Vec<AppCommand> = dropped.into_iter().take(1).map(AppCommand::Open).collect();
        commands.extend(self.shortcuts(&ctx));
        commands.extend(self.presenter_keys(&ctx));
        self.step_presenter(dt as f64);
        if self.present.presenting {
            commands.extend(self.presentation(ui, dt));
            commands.extend(self.unsaved_prompt(&ctx));
            commands.extend(self.toasts.show(&ctx));
            self.end_frame(&ctx, commands, now);
            return;
        }
        commands.extend(self.menu_bar(ui));
        commands.extend(self.status_bar(ui));
        // Side panels keep the width they are given (content scrolls rather than widening
        // them); each folds to a thin strip from its own button.
        let width = |ui: &Ui| ui.ctx().content_rect().width();
        if self.settings.show_scene_panel {
            let max = (0.4 * width(ui)).max(220.0);
            egui::Panel::left("scene_panel").default_size(270.0).size_range(200.0..=max).show(ui, |ui| {
                if fold_button(ui, "<<", "fold the scene panel") {
                    self.settings.show_scene_panel = false;
                }
                egui::ScrollArea::both().auto_shrink([false, false]).show(ui, |ui| {
                    let bounds = self.trace.bounds;
                    commands.extend(panels::scene_panel(ui, &self.doc, self.selected_part, &bounds));
                    if let Some(r) = &self.doc.report {
                        ui.separator();
                        egui::CollapsingHeader::new("Import report").show(ui, |ui| {
                            ui.label(egui::RichText::new(r).monospace());
                        });
                    }
                    if !self.doc.warnings.is_empty() {
                        ui.separator();
                        let n = self.doc.warnings.len();
                        let title = count(n, "warning");
                        egui::CollapsingHeader::new(title).show(ui, |ui| {
                            for w in self.doc.warnings.iter().take(200) {
                                ui.label(w);
                            }
                        });
                    }
                });
            });
        } else {
            egui::Panel::left("scene_panel_folded").exact_size(22.0).resizable(false).show(ui, |ui| {
                if fold_button(ui, ">>", "show the scene panel") {
                    self.settings.show_scene_panel = true;
                }
            });
        }
        if self.settings.show_side_panel {
            let max = (0.4 * width(ui)).max(260.0);
            egui::Panel::right("side_panel")
                .default_size(330.0)
                .size_range(240.0..=max)
                .show(ui, |ui| commands.extend(self.side_panel(ui)));
        } else {
            egui::Panel::right("side_panel_folded").exact_size(22.0).resizable(false).show(ui, |ui| {
                if fold_button(ui, "<<", "show the side panel") {
                    self.settings.show_side_panel = true;
                }
            });
        }
        egui::CentralPanel::no_frame().show(ui, |ui| commands.extend(self.viewport(ui, dt)));
        commands.extend(self.unsaved_prompt(&ctx));
        commands.extend(self.file_browser(&ctx));
        self.still_window(&ctx);
        commands.extend(self.continuity_window(&ctx));
        commands.extend(self.toasts.show(&ctx));
        self.end_frame(&ctx, commands, now);
    }

    /// The frame's commands carried out, the window told what changed, the film uploaded.
    fn end_frame(&mut self, ctx: &egui::Context, commands: Vec<AppCommand>, now: Instant) {
        // The window's close button: unsaved edits ask first.
        if ctx.input(|i| i.viewport().close_requested()) && !self.quitting && self.history.is_modified() {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.prompt.get_or_insert(Pending::Quit);
        }
        self.apply(commands);
        if self.present.full_screen != self.present.presenting {
            self.present.full_screen = self.present.presenting;
            ctx.send_viewport_cmd(egui::ViewportCommand::Fullscreen(self.present.presenting));
        }
        if self.quitting {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        let title = format!("{} - Freeform Workbench", self.title());
        if title != self.title_shown {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title_shown = title;
        }
        self.popup_last_frame = ctx.any_popup_open();
        self.send_held_camera();
        let rendering = self.update_film(ctx) || self.camera_held || self.presenter_moving();
        self.take_screenshot_if_converged();
        self.poll_still();
        self.ui_ms = 0.9 * self.ui_ms + 0.1 * now.elapsed().as_secs_f32() * 1e3;
        let busy = self.job.is_some() || self.dialog.is_some() || self.screenshot.is_some() || self.still.is_some();
        if rendering || busy {
            ctx.request_repaint();
        } else {
            ctx.request_repaint_after(Duration::from_millis(200));
        }
    }
}

/// `n` things: "1 patch", "2 patches", "0 triangles" (the plurals the workbench uses).
pub fn count(n: usize, one: &str) -> String {
    match (n, one) {
        (1, _) => format!("1 {one}"),
        (_, "patch") => format!("{n} patches"),
        _ => format!("{n} {one}s"),
    }
}

/// A line of the log on stderr (the smoke test waits for them).
pub fn log(line: &str) {
    eprintln!("freeform: {line}");
}

/// A small button that folds or unfolds a side panel (`hint` is also its accessible name).
fn fold_button(ui: &mut Ui, text: &str, hint: &str) -> bool {
    let r = ui.add(egui::Button::new(text).small()).on_hover_text(hint);
    r.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, hint));
    r.clicked()
}

/// The analysis F6 turns to: off, zebra, curvature, isoparms, draft, off again.
pub fn next_analysis(a: Option<renderer::analysis::Analysis>) -> Option<renderer::analysis::Analysis> {
    use renderer::analysis::Analysis;
    let names = Analysis::NAMES;
    let next = match a {
        None => Some(names[0]),
        Some(a) => names.iter().position(|n| *n == a.name()).and_then(|k| names.get(k + 1).copied()),
    };
    next.and_then(Analysis::named)
}

#[cfg(test)]
mod tests {
    #[test]
    fn counts_are_singular_for_one() {
        assert_eq!(super::count(1, "part"), "1 part");
        assert_eq!(super::count(0, "part"), "0 parts");
        assert_eq!(super::count(1, "patch"), "1 patch");
        assert_eq!(super::count(32, "patch"), "32 patches");
        assert_eq!(super::count(2, "triangle"), "2 triangles");
    }
}
