//! The workbench window: `freeform` with no arguments, or `freeform gui [FILE]`.
//!
//! The UI owns a [`RenderSession`] and only ever sends it commands and copies its film: a
//! camera move is `set_camera`, a material or cutting-plane edit a new `Scene` with the same
//! `TraceScene`, a geometry edit (hiding or moving a part) a `TraceScene` built on a job
//! thread ([`jobs`]). The film is tone mapped and uploaded only when the session has new
//! tiles, at most about 30 times a second.
//!
//! - [`doc`]: the loaded scene and the user's changes on top of it.
//! - [`panels`]: the scene and material panels.
//! - [`viewport`]: camera controls and the film texture.
//! - [`jobs`]: import and build off the UI thread, with cancel.

pub mod doc;
pub mod jobs;
pub mod panels;
pub mod viewport;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use egui::{Key, PointerButton, Sense, Ui};
use inspectors::Command as Inspect;
use inspectors::btf_sphere::BtfSphere;
use inspectors::light_samples::LightSampleView;
use inspectors::patch::{PatchInspector, Pick};
use inspectors::trim_view::TrimView;
use renderer::camera::Camera;
use renderer::material::shaders::Shader;
use renderer::render::scene_camera;
use renderer::scene::{Scene, clip_ray};
use renderer::session::{RenderSession, SessionConfig, SessionSettings};
use renderer::tonemap::{Operator, ToneMap};
use renderer::trace_scene::{GeometrySettings, TraceScene};
use serde::{Deserialize, Serialize};

use self::doc::Document;
use self::jobs::{Job, Output};
use self::panels::Changed;
use self::viewport::{FilmTexture, Motion};

/// Tone mapping as the settings name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Tone {
    /// Filmic with automatic exposure under an HDR environment, else linear.
    Auto,
    Linear,
    Logarithmic,
    Reinhard,
    Filmic,
}

/// What persists between runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Most recent first.
    pub recent: Vec<PathBuf>,
    /// Film pixels per screen pixel (the session previews coarser still while moving).
    pub render_scale: f32,
    pub samples_per_pixel: u32,
    pub tone: Tone,
    pub exposure_ev: f32,
    /// Light samples per camera sample for a newly opened environment map.
    pub environment_samples: u32,
    pub show_scene_panel: bool,
    pub show_side_panel: bool,
    /// Render threads; 0: one per core.
    pub render_threads: usize,
    /// Interleaved light samples with the discontinuity buffer over blocks of 3x3 or 5x5
    /// pixels; 0: off.
    pub interleave: u32,
    /// With interleaving: camera rays per sample on pixels at a discontinuity.
    pub edge_rays: u32,
    /// IGES models as the paper's bicubic patches within this tolerance (relative to the
    /// diagonal), for comparison; `None`: exact, the file's own surfaces.
    pub bicubic: Option<f64>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            recent: Vec::new(),
            render_scale: 0.5,
            samples_per_pixel: 64,
            tone: Tone::Auto,
            exposure_ev: 0.0,
            environment_samples: 16,
            show_scene_panel: true,
            show_side_panel: true,
            render_threads: 0,
            interleave: 0,
            edge_rays: 2,
            bicubic: None,
        }
    }
}

const MAX_RECENT: usize = 10;

impl Settings {
    pub fn add_recent(&mut self, p: &Path) {
        let p = std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        self.recent.retain(|q| *q != p);
        self.recent.insert(0, p);
        self.recent.truncate(MAX_RECENT);
    }

    /// How IGES models are imported (an unusable tolerance from a settings file: exact).
    pub fn load_options(&self) -> import::LoadOptions {
        let cache_dir = import::cache::default_dir();
        match self.bicubic.filter(|t| *t > 0.0 && t.is_finite()) {
            Some(tolerance) => {
                import::LoadOptions { tolerance, conversion: import::iges::Conversion::Bicubic, cache_dir }
            }
            None => import::LoadOptions { cache_dir, ..import::LoadOptions::default() },
        }
    }

    pub fn tone_map(&self, hdr_scene: bool) -> ToneMap {
        let (operator, auto_exposure) = match self.tone {
            Tone::Auto if hdr_scene => (Operator::Filmic, true),
            Tone::Auto | Tone::Linear => (Operator::Linear, false),
            Tone::Logarithmic => (Operator::Logarithmic { white: 100.0 }, true),
            Tone::Reinhard => (Operator::Reinhard { white: 8.0 }, true),
            Tone::Filmic => (Operator::Filmic, true),
        };
        ToneMap { operator, exposure_ev: self.exposure_ev, auto_exposure }
    }
}

/// Which tab the right-hand panel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SideTab {
    Materials,
    Inspector,
    LightSamples,
    Btf,
}

/// A file dialog running on its own thread.
enum Dialog {
    Open(Receiver<Option<PathBuf>>),
    Environment(Receiver<Option<PathBuf>>),
    Screenshot(Receiver<Option<PathBuf>>),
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
    pub pick: Option<Pick>,
    pub patch_inspector: PatchInspector,
    pub trim_view: TrimView,
    pub light_view: LightSampleView,
    pub btf_view: BtfSphere,
    /// The BTF the BTF tab shows.
    pub btf_index: usize,
    pub side_tab: SideTab,
    pub film: FilmTexture,
    /// Scenes sent to the session (for the status line and the tests).
    pub scenes_sent: u64,
    pub screenshot: Option<PathBuf>,
    dialog: Option<Dialog>,
    last_upload: Instant,
    last_frame: Instant,
    /// Smoothed UI frames per second.
    pub ui_fps: f32,
    /// Where the viewport was drawn last frame.
    pub viewport_rect: egui::Rect,
    /// Milliseconds the last frame spent in [`Workbench::ui`] (smoothed), the film upload included.
    pub ui_ms: f32,
}

impl Workbench {
    /// The workbench on the built-in default scene; `open` starts loading a file at once.
    pub fn new(settings: Settings, open: Option<PathBuf>) -> Workbench {
        let scene = import::default_scene();
        let trace = TraceScene::build(&scene, &GeometrySettings::default());
        let camera = scene_camera(&scene);
        let mut wb = Workbench {
            settings,
            doc: Document::new(scene.clone(), None, Vec::new()),
            scene: Arc::new(scene),
            trace: Arc::new(trace),
            camera,
            session: None,
            film_size: [320, 240],
            job: None,
            rebuild_pending: false,
            status: "default scene: open a file (File > Open) or drop one on the window".into(),
            selected_part: None,
            pick: None,
            patch_inspector: PatchInspector::default(),
            trim_view: TrimView::default(),
            light_view: LightSampleView::default(),
            btf_view: BtfSphere::default(),
            btf_index: 0,
            side_tab: SideTab::Materials,
            film: FilmTexture::default(),
            scenes_sent: 0,
            screenshot: None,
            dialog: None,
            last_upload: Instant::now(),
            last_frame: Instant::now(),
            ui_fps: 0.0,
            viewport_rect: egui::Rect::NOTHING,
            ui_ms: 0.0,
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
            ..SessionSettings::new(w, h, self.settings.samples_per_pixel)
        }
    }

    fn start_session(&mut self) {
        let threads = match self.settings.render_threads {
            0 => rayon::current_num_threads(),
            n => n,
        };
        let config = SessionConfig { local_threads: threads, ..SessionConfig::default() };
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
        self.rebuild_pending = false;
        self.status = format!("opening {}", path.display());
        self.job = Some(if jobs::is_environment(&path) {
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

    /// Takes a finished job's result.
    pub fn poll_job(&mut self) {
        let Some(result) = self.job.as_ref().and_then(Job::poll) else { return };
        let label = self.job.take().map(|j| j.label).unwrap_or_default();
        match result {
            Err(e) => self.status = format!("{label} failed: {e}"),
            Ok(Output::Opened { path, scene, warnings, report, trace }) => {
                self.settings.add_recent(&path);
                let n = warnings.len();
                self.status = format!(
                    "{}: {} patches, {} triangles, {} parts{}",
                    path.display(),
                    scene.patches.len(),
                    scene.triangles.len(),
                    scene.parts.len().max(1),
                    match n {
                        0 => String::new(),
                        1 => "; 1 warning (see the scene panel)".into(),
                        n => format!("; {n} warnings (see the scene panel)"),
                    }
                );
                if let Some(w) = warnings.first() {
                    self.status.push_str(&format!("; {w}"));
                }
                self.doc = Document::new(scene, Some(path), warnings);
                self.doc.report = report;
                self.camera = scene_camera(&self.doc.base);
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
                }
                self.doc.base.environment = Some(env);
                self.shading_changed();
            }
            Ok(Output::Rebuilt { scene, trace }) => {
                self.set_scene(Arc::new(scene), Arc::new(trace));
                self.status =
                    format!("{} patches, {} triangles in view", self.scene.patches.len(), self.scene.triangles.len());
            }
        }
        // The log on stderr: what was opened or went wrong (the smoke test waits for it).
        eprintln!("freeform: {}", self.status);
        if self.rebuild_pending {
            self.rebuild_pending = false;
            self.geometry_changed();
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
        let mut s = (*self.scene).clone();
        s.materials = self.doc.materials.clone();
        s.lights = self.doc.base.lights.clone();
        s.clip_planes = self.doc.clip_planes.clone();
        s.environment = self.doc.base.environment.clone();
        let trace = self.trace.clone();
        self.set_scene(Arc::new(s), trace);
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

    fn apply_changes(&mut self, c: Changed) {
        if c.geometry {
            self.geometry_changed();
        } else if c.shading {
            self.shading_changed();
        }
    }

    pub fn set_camera(&mut self, cam: Camera) {
        if cam != self.camera && cam.eye.is_finite() && cam.target.is_finite() && cam.eye != cam.target {
            self.camera = cam;
            self.send(|s| s.set_camera(cam));
        }
    }

    pub fn frame_all(&mut self) {
        let cam = viewport::frame_all(&self.camera, &self.trace.bounds);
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
        let ray = clip_ray(&self.scene.clip_planes, self.camera.frame(w, h).ray(x, y));
        match self.trace.intersect(&ray) {
            Some(hit) => {
                let p = Pick::new(&hit, &self.trace, &self.scene);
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
    }

    /// Applies what an inspector asked for.
    pub fn apply_inspector(&mut self, c: Inspect) {
        match c {
            Inspect::SelectPatch(None) => self.pick = None,
            Inspect::SelectPatch(Some(p)) => self.selected_part = self.doc.part_of_composed_patch(p),
            Inspect::SelectSurface(s) => self.trim_view.surface = s,
            Inspect::ShowControlNet(b) => self.patch_inspector.show_control_net = b,
            Inspect::ShowSubPatches(b) => self.patch_inspector.show_subpatches = b,
            Inspect::SetLightSamples { k, .. } => {
                if let Some(env) = &mut self.doc.base.environment {
                    env.samples = k.max(1);
                    self.shading_changed();
                }
            }
            Inspect::SetBtfScheme(scheme) => {
                let btf = self.btf_index.min(self.scene.btfs.len().saturating_sub(1)) as u32;
                let n = self.doc.set_btf_scheme(btf, scheme);
                self.status = format!("{n} material(s) of BTF {btf} shaded with {}", scheme.name());
                if n > 0 {
                    self.shading_changed();
                }
            }
            Inspect::SetEnvironmentRotation(r) => {
                if let Some(env) = &mut self.doc.base.environment {
                    let mut m = (*env.map).clone();
                    m.rotation = r;
                    env.map = Arc::new(m);
                    self.shading_changed();
                }
            }
        }
    }

    fn start_dialog(&mut self, kind: u8) {
        let (tx, rx) = channel();
        let dir = self.settings.recent.first().and_then(|p| p.parent()).map(Path::to_path_buf);
        let spawned = std::thread::Builder::new().name("file-dialog".into()).spawn(move || {
            let mut d = rfd::FileDialog::new();
            if let Some(dir) = dir {
                d = d.set_directory(dir);
            }
            let r = match kind {
                0 => d
                    .add_filter("models and scenes", &["igs", "iges", "toml", "obj", "txt", "bez"])
                    .add_filter("all files", &["*"])
                    .pick_file(),
                1 => d.add_filter("environment maps", &["hdr", "exr"]).pick_file(),
                _ => d
                    .add_filter("PNG", &["png"])
                    .add_filter("OpenEXR", &["exr"])
                    .set_file_name("freeform.png")
                    .save_file(),
            };
            let _ = tx.send(r);
        });
        if spawned.is_err() {
            self.status = "cannot start the file dialog".into();
            return;
        }
        self.dialog = Some(match kind {
            0 => Dialog::Open(rx),
            1 => Dialog::Environment(rx),
            _ => Dialog::Screenshot(rx),
        });
    }

    fn poll_dialog(&mut self) {
        let (rx, kind) = match &self.dialog {
            Some(Dialog::Open(rx)) => (rx, 0),
            Some(Dialog::Environment(rx)) => (rx, 1),
            Some(Dialog::Screenshot(rx)) => (rx, 2),
            None => return,
        };
        let r = match rx.try_recv() {
            Ok(r) => r,
            Err(std::sync::mpsc::TryRecvError::Empty) => return,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => None,
        };
        self.dialog = None;
        match (r, kind) {
            (None, _) => {
                self.status =
                    "no file chosen (without a desktop portal or zenity there is no dialog: drop the file on the window or pass it on the command line)".into()
            }
            (Some(p), 2) => self.request_screenshot(p),
            (Some(p), _) => self.open(p),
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
        let tone = self.settings.tone_map(self.scene.environment.is_some());
        self.status = match crate::output::write_image(&film.to_film(), &path, &tone) {
            Ok(()) => {
                format!("wrote {} ({}x{}, {} spp)", path.display(), film.width, film.height, film.samples_per_pixel)
            }
            Err(e) => format!("{e:#}"),
        };
    }

    /// Copies and uploads the film when the session has new tiles (at most ~30 times a second
    /// while it renders).
    fn update_film(&mut self, ctx: &egui::Context) -> bool {
        let Some(session) = &self.session else { return false };
        let st = session.stats();
        let key = (st.generation, st.samples_per_pixel, st.tiles_done);
        let due = self.last_upload.elapsed() >= Duration::from_millis(33) || st.converged;
        if self.film.is_stale(key) && (due || self.film.texture.is_none()) {
            let film = session.film();
            let tone = self.settings.tone_map(self.scene.environment.is_some());
            self.film.upload(ctx, &film, &tone, key);
            self.last_upload = Instant::now();
        }
        !st.converged
    }

    /// Draws the whole workbench.
    pub fn ui(&mut self, ui: &mut Ui) {
        let ctx = ui.ctx().clone();
        let now = Instant::now();
        let dt = now.duration_since(self.last_frame).as_secs_f32().clamp(1e-4, 0.25);
        self.last_frame = now;
        self.ui_fps = if self.ui_fps == 0.0 { 1.0 / dt } else { 0.9 * self.ui_fps + 0.1 / dt };
        self.poll_job();
        self.poll_dialog();
        let dropped: Vec<PathBuf> = ctx.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
        if let Some(p) = dropped.into_iter().next() {
            self.open(p);
        }
        self.menu_bar(ui);
        self.status_bar(ui);
        if self.settings.show_scene_panel {
            egui::Panel::left("scene_panel").default_size(300.0).size_range(200.0..=520.0).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    let bounds = self.trace.bounds;
                    let c = panels::scene_panel(ui, &mut self.doc, &mut self.selected_part, &bounds);
                    if let Some(r) = &self.doc.report {
                        ui.separator();
                        egui::CollapsingHeader::new("Import report").show(ui, |ui| {
                            ui.label(egui::RichText::new(r).monospace());
                        });
                    }
                    if !self.doc.warnings.is_empty() {
                        ui.separator();
                        egui::CollapsingHeader::new(format!("{} warnings", self.doc.warnings.len())).show(ui, |ui| {
                            for w in self.doc.warnings.iter().take(200) {
                                ui.label(w);
                            }
                        });
                    }
                    self.apply_changes(c);
                });
            });
        }
        if self.settings.show_side_panel {
            egui::Panel::right("side_panel")
                .default_size(360.0)
                .size_range(240.0..=460.0)
                .show(ui, |ui| self.side_panel(ui));
        }
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport(ui, dt));
        let rendering = self.update_film(&ctx);
        self.take_screenshot_if_converged();
        if ctx.input(|i| i.modifiers.command && i.key_pressed(Key::Q)) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        self.ui_ms = 0.9 * self.ui_ms + 0.1 * now.elapsed().as_secs_f32() * 1e3;
        if rendering || self.job.is_some() || self.dialog.is_some() || self.screenshot.is_some() {
            ctx.request_repaint();
        } else {
            ctx.request_repaint_after(Duration::from_millis(200));
        }
    }

    fn menu_bar(&mut self, ui: &mut Ui) {
        egui::Panel::top("menu").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.menu_button("File", |ui| {
                    if ui.button("Open…").clicked() {
                        self.start_dialog(0);
                    }
                    if ui.button("Open environment map…").clicked() {
                        self.start_dialog(1);
                    }
                    ui.menu_button("Recent", |ui| {
                        if self.settings.recent.is_empty() {
                            ui.weak("none yet");
                        }
                        for p in self.settings.recent.clone() {
                            if ui.button(p.display().to_string()).clicked() {
                                self.open(p);
                            }
                        }
                    });
                    if ui.button("Screenshot…").clicked() {
                        self.start_dialog(2);
                    }
                    if ui.button("Quit (Ctrl+Q)").clicked() {
                        ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                    }
                    if ui.button("Default scene").clicked() {
                        self.job = None;
                        let scene = import::default_scene();
                        let trace = TraceScene::build(&scene, &GeometrySettings::default());
                        self.doc = Document::new(scene, None, Vec::new());
                        self.camera = scene_camera(&self.doc.base);
                        let cam = self.camera;
                        self.set_scene(Arc::new(self.doc.compose()), Arc::new(trace));
                        self.send(|s| s.set_camera(cam));
                    }
                });
                ui.menu_button("View", |ui| {
                    ui.checkbox(&mut self.settings.show_scene_panel, "Scene panel");
                    ui.checkbox(&mut self.settings.show_side_panel, "Side panel");
                    let mut scale = self.settings.render_scale;
                    ui.add(egui::Slider::new(&mut scale, 0.125..=1.0).text("render scale"));
                    let mut threads = self.settings.render_threads;
                    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
                    let r = ui.add(egui::Slider::new(&mut threads, 0..=cores).text("render threads (0: all cores)"));
                    if r.drag_stopped() || (r.changed() && !r.dragged()) {
                        self.settings.render_threads = threads;
                        // A new session with the new pool (the old one stops as it drops).
                        self.session = None;
                        self.start_session();
                        self.film.invalidate();
                    } else if r.changed() {
                        self.settings.render_threads = threads;
                    }
                    self.settings.render_scale = scale;
                    let mut spp = self.settings.samples_per_pixel;
                    if ui
                        .add(egui::Slider::new(&mut spp, 1..=1024).logarithmic(true).text("samples per pixel"))
                        .changed()
                    {
                        self.settings.samples_per_pixel = spp;
                        let s = self.session_settings();
                        self.send(|x| x.set_settings(s));
                    }
                    let before = (self.settings.interleave, self.settings.edge_rays);
                    let name = |b: u32| match b {
                        3 => "3x3 + filter",
                        5 => "5x5 + filter",
                        _ => "off",
                    };
                    ui.label("interleaved light samples");
                    ui.horizontal(|ui| {
                        for b in [0, 3, 5] {
                            ui.radio_value(&mut self.settings.interleave, b, name(b));
                        }
                    });
                    let max = renderer::interleave::MAX_EDGE_RAYS;
                    ui.add_enabled(
                        self.settings.interleave > 1,
                        egui::Slider::new(&mut self.settings.edge_rays, 1..=max).text("camera rays at edges"),
                    )
                    .on_hover_text(
                        "rays per sample on pixels at a discontinuity, whose sampling noise the filter leaves",
                    );
                    if before != (self.settings.interleave, self.settings.edge_rays) {
                        let s = self.session_settings();
                        self.send(|x| x.set_settings(s));
                    }
                    let before = (self.settings.tone, self.settings.exposure_ev);
                    egui::ComboBox::from_label("tone mapping")
                        .selected_text(format!("{:?}", self.settings.tone))
                        .show_ui(ui, |ui| {
                            for t in [Tone::Auto, Tone::Linear, Tone::Logarithmic, Tone::Reinhard, Tone::Filmic] {
                                ui.selectable_value(&mut self.settings.tone, t, format!("{t:?}"));
                            }
                        });
                    ui.add(egui::Slider::new(&mut self.settings.exposure_ev, -8.0..=8.0).text("exposure (stops)"));
                    if before != (self.settings.tone, self.settings.exposure_ev) {
                        // Re-map the film on show.
                        self.film.invalidate();
                    }
                    ui.separator();
                    let before = self.settings.bicubic;
                    ui.label("IGES surfaces");
                    ui.horizontal(|ui| {
                        ui.radio_value(&mut self.settings.bicubic, None, "exact")
                            .on_hover_text("the file's own NURBS, as rational Bézier patches of their degree");
                        let fitted = self.settings.bicubic.unwrap_or(1e-6);
                        ui.radio_value(&mut self.settings.bicubic, Some(fitted), "bicubic (the paper's)")
                            .on_hover_text("fitted by bicubic patches within a tolerance, for comparison");
                    });
                    let mut reopen = before != self.settings.bicubic;
                    if let Some(mut t) = self.settings.bicubic {
                        let slider = egui::Slider::new(&mut t, 1e-8..=1e-2).logarithmic(true);
                        let r = ui.add(slider.text("bicubic tolerance (of the diagonal)"));
                        self.settings.bicubic = Some(t);
                        reopen |= r.drag_stopped() || (r.changed() && !r.dragged());
                    }
                    // The open model again, with the new conversion.
                    if reopen && let Some(p) = self.doc.path.clone().filter(|p| import::is_iges(p)) {
                        self.open(p);
                    }
                });
                ui.separator();
                ui.label(self.doc.title());
            });
        });
    }

    fn status_bar(&mut self, ui: &mut Ui) {
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                if let Some(j) = &self.job {
                    ui.spinner();
                    ui.label(format!("{} ({:.1} s)", j.label, j.started.elapsed().as_secs_f32()));
                    if ui.button("Cancel").clicked() {
                        self.cancel_job();
                    }
                    ui.separator();
                }
                if let Some(s) = &self.session {
                    let st = s.stats();
                    ui.label(format!("{:.0} fps ({:.1} ms)", self.ui_fps, self.ui_ms)).on_hover_text(
                        "frames per second of the window, and the time each spends in the workbench's code",
                    );
                    ui.separator();
                    ui.label(format!("{:.2} Mrays/s", st.rays_per_second / 1e6));
                    ui.separator();
                    ui.label(format!("{} / {} spp", st.samples_per_pixel, self.settings.samples_per_pixel));
                    ui.separator();
                    ui.label(if st.converged {
                        format!("converged in {:.2} s", st.converge_seconds.unwrap_or(0.0))
                    } else {
                        format!(
                            "{:.0} % ({:.1} passes/s)",
                            100.0 * st.samples_per_pixel as f64 / self.settings.samples_per_pixel.max(1) as f64,
                            st.frames_per_second
                        )
                    });
                    ui.separator();
                    ui.label(format!("{}x{}", self.film_size[0], self.film_size[1]));
                    ui.separator();
                }
                ui.label(&self.status);
            });
        });
    }

    fn side_panel(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.side_tab, SideTab::Materials, "Materials");
            ui.selectable_value(&mut self.side_tab, SideTab::Inspector, "Inspector");
            ui.selectable_value(&mut self.side_tab, SideTab::LightSamples, "Light samples");
            ui.selectable_value(&mut self.side_tab, SideTab::Btf, "BTF");
        });
        ui.separator();
        egui::ScrollArea::vertical().show(ui, |ui| match self.side_tab {
            SideTab::Materials => {
                let c = panels::material_panel(ui, &mut self.doc.materials);
                self.apply_changes(c);
            }
            SideTab::Inspector => {
                let mut cmds = self.patch_inspector.ui(ui, self.pick.as_ref());
                ui.separator();
                cmds.extend(self.trim_view.ui(ui, &self.scene, &self.trace, self.pick.as_ref()));
                for c in cmds {
                    self.apply_inspector(c);
                }
            }
            SideTab::LightSamples => match &self.scene.environment {
                Some(env) => {
                    let env = env.clone();
                    self.light_view.block = self.session_settings().interleave;
                    for c in self.light_view.ui(ui, &env) {
                        self.apply_inspector(c);
                    }
                }
                None => {
                    ui.label("No environment map: File > Open environment map, or drop a .hdr or .exr file.");
                }
            },
            SideTab::Btf => {
                let btfs = self.scene.btfs.clone();
                if btfs.is_empty() {
                    ui.label("The scene has no BTF material.");
                    return;
                }
                // Each BTF by the materials that use it.
                let name = |i: usize| {
                    let users: Vec<&str> = (self.doc.materials.iter())
                        .filter(|m| matches!(m.shader, Some(Shader::Btf { btf, .. }) if btf as usize == i))
                        .map(|m| m.name.as_str())
                        .collect();
                    if users.is_empty() { format!("BTF {i}") } else { format!("BTF {i}: {}", users.join(", ")) }
                };
                egui::ComboBox::from_label("BTF").selected_text(name(self.btf_index.min(btfs.len() - 1))).show_ui(
                    ui,
                    |ui| {
                        for i in 0..btfs.len() {
                            ui.selectable_value(&mut self.btf_index, i, name(i));
                        }
                    },
                );
                let btf = &btfs[self.btf_index.min(btfs.len() - 1)];
                for c in self.btf_view.ui(ui, btf) {
                    self.apply_inspector(c);
                }
            }
        });
    }

    fn viewport(&mut self, ui: &mut Ui, dt: f32) {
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
        if size != self.film_size {
            self.film_size = size;
            let s = self.session_settings();
            self.send(|x| x.set_settings(s));
        }
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, egui::Color32::from_gray(20));
        if let Some(t) = &self.film.texture {
            let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
            painter.image(t.id(), rect, uv, egui::Color32::WHITE);
        }
        if let Some(p) = &self.pick {
            p.draw_overlay(&painter, rect, &self.camera, &self.patch_inspector.overlay());
        }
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
        if response.dragged_by(PointerButton::Primary) {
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
                self.frame_all();
            }
        }
        if !m.is_still() {
            let size = self.trace.bounds.diagonal().max(1e-9);
            let cam = viewport::apply(&self.camera, &m, size, rect.height());
            self.set_camera(cam);
            ui.ctx().request_repaint();
        }
        if response.clicked()
            && let Some(pos) = response.interact_pointer_pos()
        {
            let [w, h] = self.film_size;
            let x = (pos.x - rect.left()) / rect.width().max(1.0) * w as f32;
            let y = (pos.y - rect.top()) / rect.height().max(1.0) * h as f32;
            self.pick_pixel(x as f64, y as f64);
        }
    }
}

/// The eframe application around a [`Workbench`].
pub struct App {
    pub wb: Workbench,
}

const SETTINGS_KEY: &str = "freeform-workbench";

impl App {
    pub fn new(cc: &eframe::CreationContext<'_>, open: Option<PathBuf>) -> App {
        let settings = cc.storage.and_then(|s| eframe::get_value::<Settings>(s, SETTINGS_KEY)).unwrap_or_default();
        App { wb: Workbench::new(settings, open) }
    }
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.wb.ui(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, SETTINGS_KEY, &self.wb.settings);
    }
}

/// Opens the window (on `file`, or the default scene) and runs until it is closed.
pub fn run(file: Option<PathBuf>) -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Freeform Workbench")
            .with_inner_size([1280.0, 800.0])
            .with_drag_and_drop(true),
        ..eframe::NativeOptions::default()
    };
    eframe::run_native("Freeform Workbench", options, Box::new(move |cc| Ok(Box::new(App::new(cc, file))))).map_err(
        |e| {
            anyhow::anyhow!(
                "cannot open the workbench window: {e} (without a display, `freeform render` writes an image)"
            )
        },
    )
}
