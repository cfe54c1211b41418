//! The menu bar: files, the view and render settings, the IGES conversion.

use egui::Ui;
use egui::containers::menu::{MenuButton, MenuConfig};

use super::command::AppCommand;
use super::dialogs::DialogKind;
use super::gizmo::GizmoMode;
use super::viewport::View;
use super::{Tone, Workbench};

/// A menu with settings to type into: it stays open until a click outside it.
fn stays_open() -> MenuConfig {
    MenuConfig::new().close_behavior(egui::PopupCloseBehavior::CloseOnClickOutside)
}

impl Workbench {
    /// The menu bar; the settings it shows are edited in place, the rest is asked for.
    pub(super) fn menu_bar(&mut self, ui: &mut Ui) -> Vec<AppCommand> {
        let mut out = Vec::new();
        egui::Panel::top("menu").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.menu_button("File", |ui| {
                    if ui.button("Open…").clicked() {
                        out.push(AppCommand::Dialog(DialogKind::Open));
                    }
                    if ui.button("Open environment map…").clicked() {
                        out.push(AppCommand::Dialog(DialogKind::Environment));
                    }
                    ui.menu_button("Recent", |ui| {
                        if self.settings.recent.is_empty() {
                            ui.weak("none yet");
                        }
                        for p in &self.settings.recent {
                            if ui.button(p.display().to_string()).clicked() {
                                out.push(AppCommand::Open(p.clone()));
                            }
                        }
                    });
                    if ui.button("Default scene").clicked() {
                        out.push(AppCommand::DefaultScene);
                    }
                    ui.separator();
                    if ui.button("Save scene (Ctrl+S)").clicked() {
                        out.push(AppCommand::Save);
                    }
                    if ui.button("Save scene as…").clicked() {
                        out.push(AppCommand::SaveAs);
                    }
                    if ui.button("Screenshot…").clicked() {
                        out.push(AppCommand::Dialog(DialogKind::Screenshot));
                    }
                    if ui.add_enabled(self.still.is_none(), egui::Button::new("Render still…")).clicked() {
                        out.push(AppCommand::RenderStill);
                    }
                    ui.separator();
                    if ui.button("Quit (Ctrl+Q)").clicked() {
                        out.push(AppCommand::Quit);
                    }
                });
                ui.menu_button("Edit", |ui| {
                    let undo = self.history.undo_label().map_or_else(|| "Undo".to_owned(), |l| format!("Undo {l}"));
                    let redo = self.history.redo_label().map_or_else(|| "Redo".to_owned(), |l| format!("Redo {l}"));
                    let can = (self.history.undo_label().is_some(), self.history.redo_label().is_some());
                    if ui.add_enabled(can.0, egui::Button::new(undo).shortcut_text("Ctrl+Z")).clicked() {
                        out.push(AppCommand::Undo);
                    }
                    if ui.add_enabled(can.1, egui::Button::new(redo).shortcut_text("Ctrl+Shift+Z")).clicked() {
                        out.push(AppCommand::Redo);
                    }
                    ui.separator();
                    // The gizmo's mode (it shows on the selected part).
                    for (mode, key) in [(GizmoMode::Move, "G"), (GizmoMode::Rotate, "R")] {
                        let on = self.gizmo_state.mode == mode;
                        let b = egui::Button::selectable(on, format!("{} the selected part", mode.name()));
                        let r = ui.add(b.shortcut_text(key)).on_hover_text("with the gizmo's handles in the viewport");
                        if r.clicked() {
                            out.push(AppCommand::Gizmo(mode));
                        }
                    }
                });
                MenuButton::new("Camera").config(stays_open()).ui(ui, |ui| {
                    if ui.button("Scene camera").clicked() {
                        out.push(AppCommand::SceneCamera);
                    }
                    if ui.button("Frame all (F)").clicked() {
                        out.push(AppCommand::FrameAll);
                    }
                    if ui.add_enabled(self.selected_part.is_some(), egui::Button::new("Frame selection")).clicked() {
                        out.push(AppCommand::FrameSelection);
                    }
                    ui.separator();
                    for v in View::ALL {
                        if ui.button(v.name()).clicked() {
                            out.push(AppCommand::View(v));
                        }
                    }
                    ui.separator();
                    let mut ortho = self.camera.orthographic;
                    let r = ui.checkbox(&mut ortho, "Orthographic (O)");
                    if r.on_hover_text("parallel rays: the image at the target as the perspective one").changed() {
                        out.push(AppCommand::SetCamera(renderer::camera::Camera {
                            orthographic: ortho,
                            ..self.camera
                        }));
                    }
                    let mut fov = self.camera.fov_y;
                    let slider = egui::Slider::new(&mut fov, 5.0..=120.0).suffix(" degrees");
                    if ui.add(slider.text("vertical field of view")).changed() {
                        out.push(AppCommand::SetCamera(renderer::camera::Camera { fov_y: fov, ..self.camera }));
                    }
                });
                MenuButton::new("View").config(stays_open()).ui(ui, |ui| {
                    ui.checkbox(&mut self.settings.show_scene_panel, "Scene panel");
                    ui.checkbox(&mut self.settings.show_side_panel, "Side panel");
                    if ui.add(egui::Button::new("Present").shortcut_text("F5")).clicked() {
                        out.push(AppCommand::Present(true));
                    }
                    let mut scale = self.settings.render_scale;
                    ui.add(egui::Slider::new(&mut scale, 0.125..=1.0).text("render scale"));
                    let mut threads = self.settings.render_threads;
                    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
                    let r = ui.add(egui::Slider::new(&mut threads, 0..=cores).text("render threads (0: all cores)"));
                    self.settings.render_threads = threads;
                    let mut restart = r.drag_stopped() || (r.changed() && !r.dragged());
                    let fps = egui::Slider::new(&mut self.settings.target_fps, 2.0..=60.0)
                        .text("frames per second while moving");
                    let r =
                        ui.add(fps).on_hover_text("the preview shown while the view moves is sized to hold this rate");
                    restart |= r.drag_stopped() || (r.changed() && !r.dragged());
                    if restart {
                        out.push(AppCommand::RestartSession);
                    }
                    self.settings.render_scale = scale;
                    let mut spp = self.settings.samples_per_pixel;
                    if ui
                        .add(egui::Slider::new(&mut spp, 1..=1024).logarithmic(true).text("samples per pixel"))
                        .changed()
                    {
                        self.settings.samples_per_pixel = spp;
                        out.push(AppCommand::SessionSettings);
                    }
                    ui.separator();
                    out.extend(self.analysis_menu(ui));
                    if ui
                        .button("Continuity check…")
                        .on_hover_text("G0 gaps, G1 kinks and G2 curvature jumps across the patches' edges")
                        .clicked()
                    {
                        self.continuity.open = true;
                        ui.close();
                    }
                    ui.separator();
                    let before = self.settings.integrator;
                    ui.label("lighting once the view rests");
                    ui.horizontal(|ui| {
                        use renderer::integrator::Integrator;
                        ui.radio_value(&mut self.settings.integrator, Integrator::Direct, "direct")
                            .on_hover_text("lights, environment samples and mirror paths: the paper's shading");
                        ui.radio_value(&mut self.settings.integrator, Integrator::Path, "path traced")
                            .on_hover_text("global illumination: light bouncing between surfaces, converging to the reference; the view while moving stays direct");
                    });
                    if before != self.settings.integrator {
                        out.push(AppCommand::SessionSettings);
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
                        out.push(AppCommand::SessionSettings);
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
                        out.push(AppCommand::RemapFilm);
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
                    if reopen {
                        out.push(AppCommand::Reopen);
                    }
                });
                ui.separator();
                ui.label(self.title());
            });
        });
        out
    }
}

impl Workbench {
    /// View > Analysis: the surface analysis in place of the lit image (F6 steps through the
    /// modes), with each mode's main settings.
    fn analysis_menu(&self, ui: &mut egui::Ui) -> Vec<AppCommand> {
        use renderer::analysis::{Analysis, CurvatureKind};
        let mut out = Vec::new();
        ui.label("analysis (F6)");
        let current = self.analysis.map(|a| a.name());
        ui.horizontal(|ui| {
            if ui.radio(current.is_none(), "off").clicked() && current.is_some() {
                out.push(AppCommand::SetAnalysis(None));
            }
            for name in Analysis::NAMES {
                if ui.radio(current == Some(name), name).clicked() && current != Some(name) {
                    out.push(AppCommand::SetAnalysis(Analysis::named(name)));
                }
            }
        });
        let Some(mut a) = self.analysis else { return out };
        let before = a;
        match &mut a {
            Analysis::Zebra(z) => {
                ui.add(egui::Slider::new(&mut z.count, 2..=96).text("light bars"));
                ui.add(egui::Slider::new(&mut z.width, 0.05..=0.95).text("lit fraction"));
                ui.add(egui::Slider::new(&mut z.angle, -90.0..=90.0).text("bar angle (degrees)"));
                ui.checkbox(&mut z.follow_camera, "bars follow the camera");
            }
            Analysis::Curvature(c) => {
                ui.horizontal(|ui| {
                    for k in CurvatureKind::ALL {
                        ui.radio_value(&mut c.kind, k, k.name());
                    }
                });
                ui.checkbox(&mut c.log, "logarithmic scale");
                ui.checkbox(&mut c.auto, "range from the visible surfaces");
                if !c.auto {
                    let mut hi = c.range[1].abs().max(1e-12);
                    let speed = hi * 0.01;
                    if ui.add(egui::DragValue::new(&mut hi).speed(speed).prefix("range +- ")).changed() {
                        c.range = [-hi, hi];
                    }
                }
                if let Some(r) = self.scene.shading.analysis.and_then(|x| x.legend().map(|l| l.range)) {
                    ui.label(format!("shown: {:.4e} to {:.4e} ({})", r[0], r[1], c.kind.unit()));
                }
            }
            Analysis::Isoparms(i) => {
                ui.add(egui::Slider::new(&mut i.lines, 0..=15).text("lines between knot lines"));
                ui.add(egui::Slider::new(&mut i.width, 0.5..=4.0).text("line width (pixels)"));
            }
            Analysis::Highlight(l) => {
                ui.add(egui::Slider::new(&mut l.count, 2..=96).text("light lines"));
                ui.add(egui::Slider::new(&mut l.width, 0.05..=0.95).text("lit fraction"));
                let axes =
                    [("auto", glam::DVec3::ZERO), ("x", glam::DVec3::X), ("y", glam::DVec3::Y), ("z", glam::DVec3::Z)];
                ui.horizontal(|ui| {
                    ui.label("lines along");
                    for (name, v) in axes {
                        ui.radio_value(&mut l.direction, v, name);
                    }
                });
                ui.horizontal(|ui| {
                    ui.label("light plane beyond the part along +");
                    for (name, v) in axes {
                        ui.radio_value(&mut l.plane_normal, v, name);
                    }
                });
                if l.direction == l.plane_normal && l.direction != glam::DVec3::ZERO {
                    // Lines along the plane's normal meet no normal line: take another axis.
                    l.direction = axes.iter().map(|a| a.1).find(|v| *v != l.plane_normal).unwrap_or(glam::DVec3::X);
                }
            }
            Analysis::Draft(d) => {
                ui.add(egui::Slider::new(&mut d.min_angle, 0.0..=15.0).text("least draft (degrees)"));
                ui.horizontal(|ui| {
                    ui.label("pull");
                    for (name, v) in [("+x", glam::DVec3::X), ("+y", glam::DVec3::Y), ("+z", glam::DVec3::Z)] {
                        ui.radio_value(&mut d.pull, v, name);
                    }
                });
            }
        }
        if a != before {
            out.push(AppCommand::SetAnalysis(Some(a)));
        }
        out
    }
}
