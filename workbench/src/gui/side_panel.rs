//! The right-hand panel's tabs.

use egui::Ui;
use renderer::material::bsdf::Bsdf;

use super::command::AppCommand;
use super::{SideTab, Workbench, panels};

impl Workbench {
    /// The right-hand panel: materials, the inspectors, light samples, the BTF sphere, the
    /// messages. The
    /// inspectors' view state lives in them; what changes the scene is asked for.
    pub(super) fn side_panel(&mut self, ui: &mut Ui) -> Vec<AppCommand> {
        let mut out = Vec::new();
        // Tabs wrap rather than widen the panel.
        ui.horizontal_wrapped(|ui| {
            if super::fold_button(ui, ">>", "fold the side panel") {
                self.settings.show_side_panel = false;
            }
            ui.selectable_value(&mut self.side_tab, SideTab::Materials, "Materials");
            ui.selectable_value(&mut self.side_tab, SideTab::Inspector, "Inspector");
            ui.selectable_value(&mut self.side_tab, SideTab::LightSamples, "Light samples");
            ui.selectable_value(&mut self.side_tab, SideTab::Btf, "BTF");
            ui.selectable_value(&mut self.side_tab, SideTab::Environment, "Environment");
            ui.selectable_value(&mut self.side_tab, SideTab::Views, "Views");
            ui.selectable_value(&mut self.side_tab, SideTab::Messages, "Messages");
        });
        ui.separator();
        egui::ScrollArea::both().auto_shrink([false, false]).show(ui, |ui| match self.side_tab {
            SideTab::Materials => out.extend(panels::material_panel(ui, &self.doc.materials)),
            SideTab::Inspector => {
                let mut cmds = self.patch_inspector.ui(ui, self.pick.as_ref());
                ui.separator();
                cmds.extend(self.trim_view.ui(ui, &self.scene, &self.trace, self.pick.as_ref()));
                out.extend(cmds.into_iter().map(AppCommand::Inspect));
            }
            SideTab::LightSamples => match &self.scene.shading.environment {
                Some(env) => {
                    let env = env.clone();
                    self.light_view.block = self.session_settings().interleave;
                    out.extend(self.light_view.ui(ui, &env).into_iter().map(AppCommand::Inspect));
                }
                None => {
                    ui.label("No environment map: File > Open environment map, or drop a .hdr or .exr file.");
                }
            },
            SideTab::Environment => out.extend(self.environment_panel(ui)),
            SideTab::Views => out.extend(self.views_panel(ui)),
            SideTab::Messages => {
                ui.heading(format!("Warnings of {}", self.doc.title()));
                if self.doc.warnings.is_empty() {
                    ui.weak("none");
                }
                for w in &self.doc.warnings {
                    ui.add(egui::Label::new(w).wrap());
                }
                if !self.load_stages.is_empty() {
                    ui.separator();
                    ui.heading("Stages of the last load");
                    for (t, stage) in &self.load_stages {
                        ui.add(egui::Label::new(format!("{t:8.2} s  {stage}")).wrap());
                    }
                }
                ui.separator();
                ui.heading("Messages");
                for (t, m) in self.messages.iter().rev() {
                    let secs = t.duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
                    let (h, min, s) = ((secs / 3600) % 24, (secs / 60) % 60, secs % 60);
                    ui.add(egui::Label::new(format!("{h:02}:{min:02}:{s:02} UTC  {m}")).wrap());
                }
            }
            SideTab::Btf => {
                let btfs = self.scene.shading.btfs.clone();
                if btfs.is_empty() {
                    ui.label("The scene has no BTF material.");
                    return;
                }
                // Each BTF by the materials that use it.
                let name = |i: usize| {
                    let users: Vec<&str> = (self.doc.materials.iter())
                        .filter(|m| matches!(m.bsdf, Bsdf::Btf { btf, .. } if btf as usize == i))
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
                out.extend(self.btf_view.ui(ui, btf).into_iter().map(AppCommand::Inspect));
            }
        });
        out
    }
}

impl Workbench {
    /// The Environment tab: the map, its rotation (0 to 360 degrees) and intensity, and
    /// another map to open.
    fn environment_panel(&self, ui: &mut Ui) -> Vec<AppCommand> {
        let mut out = Vec::new();
        ui.heading("Environment");
        let Some(env) = &self.doc.environment else {
            ui.label("No environment map: the scene is lit by its lights.");
            if ui.button("Open environment map...").clicked() {
                out.push(AppCommand::Dialog(super::dialogs::DialogKind::Environment));
            }
            return out;
        };
        let name = self.doc.environment_file.as_ref().map_or("(from the scene)".into(), |f| f.display().to_string());
        ui.add(
            egui::Label::new(format!(
                "{name}: {} x {} texels, {} light samples",
                env.map.width, env.map.height, env.samples
            ))
            .wrap(),
        );
        let mut deg = env.map.rotation.to_degrees().rem_euclid(360.0);
        if ui.add(egui::Slider::new(&mut deg, 0.0..=360.0).suffix("°").text("rotation about +y")).changed() {
            out.push(AppCommand::Inspect(inspectors::Command::SetEnvironmentRotation(deg.to_radians())));
        }
        let mut k = env.map.intensity;
        let slider = egui::Slider::new(&mut k, 0.01..=100.0).logarithmic(true).text("intensity");
        if ui.add(slider).changed() {
            out.push(AppCommand::SetEnvironmentIntensity(k));
        }
        let mut visible = env.visible;
        let r = ui.checkbox(&mut visible, "shown behind the scene");
        if r.on_hover_text("off: the background colour behind; the map lights the scene either way").changed() {
            out.push(AppCommand::SetEnvironmentBackground(visible));
        }
        if ui.button("Open another map...").clicked() {
            out.push(AppCommand::Dialog(super::dialogs::DialogKind::Environment));
        }
        out
    }
}
