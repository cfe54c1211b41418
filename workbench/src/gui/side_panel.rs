//! The right-hand panel's tabs.

use egui::Ui;
use renderer::material::bsdf::Bsdf;

use super::command::AppCommand;
use super::{SideTab, Workbench, panels};

impl Workbench {
    /// The right-hand panel: materials, the inspectors, light samples, the BTF sphere. The
    /// inspectors' view state lives in them; what changes the scene is asked for.
    pub(super) fn side_panel(&mut self, ui: &mut Ui) -> Vec<AppCommand> {
        let mut out = Vec::new();
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.side_tab, SideTab::Materials, "Materials");
            ui.selectable_value(&mut self.side_tab, SideTab::Inspector, "Inspector");
            ui.selectable_value(&mut self.side_tab, SideTab::LightSamples, "Light samples");
            ui.selectable_value(&mut self.side_tab, SideTab::Btf, "BTF");
        });
        ui.separator();
        egui::ScrollArea::vertical().show(ui, |ui| match self.side_tab {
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
