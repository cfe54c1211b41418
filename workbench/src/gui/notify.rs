//! Notifications: toasts in the window's bottom-right corner, above the status bar. Each shows
//! its whole text, can be closed, and expires (errors last longest; hovering one holds it).
//! A warning of an import points to the Messages tab, where every warning is listed.

use std::time::{Duration, Instant};

use egui::{Align2, Color32, RichText};

use super::command::AppCommand;
use super::{SideTab, Workbench};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
    Error,
}

impl Level {
    /// How long a toast of this level stays up.
    pub fn lifetime(self) -> Duration {
        Duration::from_secs(match self {
            Level::Info => 6,
            Level::Warning => 15,
            Level::Error => 30,
        })
    }
}

#[derive(Clone, Debug)]
pub struct Toast {
    pub level: Level,
    pub text: String,
    /// It gets a button to the Messages tab.
    pub to_messages: bool,
    pub expires: Instant,
}

/// At most this many toasts are up; a new one drops the oldest.
pub const MAX_TOASTS: usize = 4;

/// The toasts up now, oldest first.
#[derive(Default)]
pub struct Toasts {
    pub list: Vec<Toast>,
}

impl Toasts {
    pub fn push(&mut self, level: Level, text: String, to_messages: bool) {
        self.list.push(Toast { level, text, to_messages, expires: Instant::now() + level.lifetime() });
        let extra = self.list.len().saturating_sub(MAX_TOASTS);
        self.list.drain(..extra);
    }

    /// Draws the toasts (dropping the expired ones first).
    pub fn show(&mut self, ctx: &egui::Context) -> Vec<AppCommand> {
        let now = Instant::now();
        self.list.retain(|t| t.expires > now);
        let Some(next) = self.list.iter().map(|t| t.expires).min() else { return Vec::new() };
        ctx.request_repaint_after(next - now);
        let mut out = Vec::new();
        let mut close = None;
        let max_width = (0.45 * ctx.content_rect().width()).clamp(220.0, 460.0);
        egui::Area::new(egui::Id::unique("toasts"))
            .anchor(Align2::RIGHT_BOTTOM, egui::vec2(-10.0, -34.0))
            .order(egui::Order::Foreground)
            .show(ctx, |ui| {
                ui.set_max_width(max_width);
                for (k, t) in self.list.iter_mut().enumerate() {
                    let (name, colour) = match t.level {
                        Level::Info => ("Note", ui.visuals().text_color()),
                        Level::Warning => ("Warning", ui.visuals().warn_fg_color),
                        Level::Error => ("Error", ui.visuals().error_fg_color),
                    };
                    let frame = egui::Frame::popup(ui.style()).stroke(egui::Stroke::new(1.0, colour));
                    let r = frame.show(ui, |ui| {
                        ui.set_width(max_width - 16.0);
                        ui.horizontal(|ui| {
                            ui.label(RichText::new(name).strong().color(colour));
                            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                                let x = ui.add(egui::Button::new("x").small().fill(Color32::TRANSPARENT));
                                x.widget_info(|| {
                                    egui::WidgetInfo::labeled(egui::Role::Button, true, "close notification")
                                });
                                if x.on_hover_text("close").clicked() {
                                    close = Some(k);
                                }
                            });
                        });
                        // Whole, however long (an error names its file and line).
                        egui::ScrollArea::vertical().id_salt(k).max_height(200.0).show(ui, |ui| {
                            ui.add(egui::Label::new(&t.text).wrap());
                        });
                        if t.to_messages && ui.button("see the Messages tab").clicked() {
                            out.push(AppCommand::SideTab(SideTab::Messages));
                        }
                    });
                    // Held while the pointer is on it.
                    if r.response.contains_pointer() {
                        t.expires = t.expires.max(now + Duration::from_secs(3));
                    }
                    ui.add_space(4.0);
                }
            });
        if let Some(k) = close {
            self.list.remove(k);
        }
        out
    }
}

impl Workbench {
    /// A toast (what it says is also the status message, so it is logged and kept in the
    /// Messages tab).
    pub fn notify(&mut self, level: Level, text: String, to_messages: bool) {
        self.toasts.push(level, text, to_messages);
    }
}
