//! The status bar.

use std::time::{Duration, Instant};

use egui::Ui;

use super::Workbench;
use super::command::AppCommand;

/// How long a message stays in the status bar (while no job runs).
pub const MESSAGE_SECONDS: f32 = 12.0;
/// How many messages the Messages tab keeps.
pub const MAX_MESSAGES: usize = 500;

impl Workbench {
    /// The status bar: the job running (with Cancel), the session's progress, the last message
    /// (for [`MESSAGE_SECONDS`] after it changed), the window's frame rate while rendering.
    pub(super) fn status_bar(&mut self, ui: &mut Ui) -> Vec<AppCommand> {
        let mut out = Vec::new();
        if self.status_shown.0 != self.status {
            self.status_shown = (self.status.clone(), Instant::now());
            if !self.status.is_empty() {
                self.messages.push((std::time::SystemTime::now(), self.status.clone()));
                let extra = self.messages.len().saturating_sub(MAX_MESSAGES);
                self.messages.drain(..extra);
            }
        }
        let age = self.status_shown.1.elapsed().as_secs_f32();
        let message = self.job.is_some() || age < MESSAGE_SECONDS;
        if message && self.job.is_none() {
            ui.ctx().request_repaint_after(Duration::from_secs_f32(MESSAGE_SECONDS - age + 0.05));
        }
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                if let Some(j) = &self.job {
                    ui.spinner();
                    ui.label(format!("{} ({:.1} s)", j.label, j.started.elapsed().as_secs_f32()));
                    // Cancel before the stage, whose text changes: the button stays put.
                    if ui.button("Cancel").clicked() {
                        out.push(AppCommand::CancelJob);
                    }
                    if let Some(stage) = j.progress.now() {
                        ui.separator();
                        if let Some(f) = stage.fraction() {
                            ui.add(egui::ProgressBar::new(f).desired_width(90.0));
                        }
                        ui.label(stage.line());
                    }
                    ui.separator();
                }
                if let Some(s) = &self.session {
                    let st = s.stats();
                    // The window repaints only while something changes: a rate when idle would
                    // be the last one seen.
                    if !st.converged {
                        ui.label(format!("{:.0} fps ({:.1} ms)", self.ui_fps, self.ui_ms)).on_hover_text(
                            "frames per second of the window, and the time each spends in the workbench's code",
                        );
                        ui.separator();
                    }
                    ui.label(format!("{:.2} Mrays/s", st.rays_per_second / 1e6));
                    ui.separator();
                    ui.label(format!("{} / {} spp", st.samples_per_pixel, self.settings.samples_per_pixel));
                    ui.separator();
                    ui.label(if st.converged {
                        format!("converged in {:.2} s", st.converge_seconds.unwrap_or(0.0))
                    } else if st.paused && self.still.is_some() {
                        "paused while the still renders".to_owned()
                    } else if st.paused {
                        "paused while the file loads".to_owned()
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
                    // A view other than the default says so, and resets on a click.
                    let (ev, tone) = (self.settings.exposure_ev, self.settings.tone);
                    if ev != 0.0 || tone != super::Tone::Auto {
                        let text = format!("{ev:+.1} EV, {}", tone.name());
                        let hint = "this scene's exposure and tone mapping (View menu; saved with the scene): click for 0 EV, auto";
                        if ui.add(egui::Button::new(text).small()).on_hover_text(hint).clicked() {
                            out.push(AppCommand::ResetView);
                        }
                        ui.separator();
                    }
                }
                if message {
                    // Cut at the window's edge; whole on hover and in the Messages tab.
                    ui.add(egui::Label::new(&self.status).truncate()).on_hover_text(&self.status);
                }
            });
        });
        out
    }
}
