//! File > Render still...: a high-resolution image of the view on show, rendered by a render
//! session of its own (the viewport's pauses meanwhile, so the still has the cores) with a
//! progress bar, the time left and Cancel; the UI never waits on it. The image is written
//! (PNG tone mapped, EXR linear) when the last pass lands.

use std::path::PathBuf;
use std::time::Instant;

use renderer::session::{RenderSession, SessionConfig, SessionSettings};
use renderer::tonemap::ToneMap;

use super::Workbench;
use super::notify::Level;

/// The form's values.
#[derive(Clone, Debug, PartialEq)]
pub struct StillForm {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub path: String,
}

/// A still being rendered.
pub struct Still {
    pub session: RenderSession,
    pub path: PathBuf,
    pub settings: SessionSettings,
    pub started: Instant,
    tone: ToneMap,
}

impl Still {
    /// Done so far (0 to 1) and the seconds left at the rate so far.
    pub fn progress(&self) -> (f64, Option<f64>) {
        let st = self.session.stats();
        let s = self.settings;
        let total = s.passes() as f64 * s.tiles() as f64;
        let done = (st.tiles_done as f64 / total.max(1.0)).clamp(0.0, 1.0);
        let secs = self.started.elapsed().as_secs_f64();
        let left = (done > 0.0).then(|| secs * (1.0 - done) / done);
        (done, left)
    }
}

/// Seconds as the progress bar shows them: `42 s`, `3 min 5 s`.
pub fn duration_text(secs: f64) -> String {
    let s = secs.max(0.0).round() as u64;
    if s < 60 { format!("{s} s") } else { format!("{} min {} s", s / 60, s % 60) }
}

impl Workbench {
    /// Opens the form, proposing the film's aspect at 1920 wide and the next free file name.
    pub fn open_still_form(&mut self) {
        let [w, h] = self.film_size;
        let height = (1920.0 * h.max(1) as f64 / w.max(1) as f64).round() as u32;
        let dir = super::dialogs::screenshot_dir();
        let path = super::dialogs::next_free_path(&dir, "freeform-still", "png").display().to_string();
        self.still_form = Some(StillForm { width: 1920, height: height.clamp(16, 16384), samples: 256, path });
    }

    /// Starts rendering the still the form asks for.
    pub fn start_still(&mut self, form: &StillForm) {
        let path = PathBuf::from(form.path.trim());
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
        if !matches!(ext.as_deref(), Some("png" | "exr")) {
            self.status = format!("a still is written as .png or .exr, not {}", path.display());
            return self.notify(Level::Error, self.status.clone(), false);
        }
        let (w, h) = (form.width.clamp(16, 16384), form.height.clamp(16, 16384));
        let settings = SessionSettings {
            samples_per_pass: 1,
            preview: false,
            ..SessionSettings { width: w, height: h, ..self.session_settings() }
        };
        let settings = SessionSettings { samples_per_pixel: form.samples.max(1), ..settings };
        let config = SessionConfig { local_threads: self.render_threads(), ..SessionConfig::default() };
        // The still frames what the viewport frames: the same camera, its own aspect.
        match RenderSession::start(self.scene.clone(), self.trace.clone(), self.camera, settings, config) {
            Ok(session) => {
                let tone = self.tone_shown();
                self.status = format!("rendering a {w}x{h} still at {} spp", settings.samples_per_pixel);
                self.still = Some(Still { session, path, settings, started: Instant::now(), tone });
            }
            Err(e) => self.status = format!("cannot render the still: {e}"),
        }
        super::log(&self.status);
    }

    pub fn cancel_still(&mut self) {
        if let Some(s) = self.still.take() {
            self.status = format!("the still {} was cancelled", s.path.display());
            super::log(&self.status);
        }
    }

    /// Writes the still once it has converged.
    pub(super) fn poll_still(&mut self) {
        let Some(still) = &self.still else { return };
        if !still.session.stats().converged {
            return;
        }
        let Some(still) = self.still.take() else { return };
        let film = still.session.film();
        let secs = still.started.elapsed().as_secs_f64();
        self.status = match crate::output::write_image(&film.to_film(), &still.path, &still.tone) {
            Ok(()) => format!(
                "wrote the still {} ({}x{}, {} spp, {})",
                still.path.display(),
                film.width,
                film.height,
                film.samples_per_pixel,
                duration_text(secs)
            ),
            Err(e) => {
                self.notify(Level::Error, format!("{e:#}"), false);
                format!("{e:#}")
            }
        };
        super::log(&self.status);
    }

    /// The form (size, samples, file, Render) and, while a still renders, its progress bar
    /// with the time left and Cancel.
    pub(super) fn still_window(&mut self, ctx: &egui::Context) {
        if let Some(still) = &self.still {
            let (done, left) = still.progress();
            let left = left.map_or("estimating".into(), |s| format!("{} left", duration_text(s)));
            let s = still.settings;
            let mut cancel = false;
            egui::Window::new("Rendering a still").collapsible(false).resizable(false).show(ctx, |ui| {
                ui.label(format!("{}x{} at {} spp: {}", s.width, s.height, s.samples_per_pixel, still.path.display()));
                ui.add(
                    egui::ProgressBar::new(done as f32)
                        .show_percentage()
                        .text(format!("{:.0} %, {left}", 100.0 * done)),
                );
                cancel = ui.button("Cancel").clicked();
            });
            if cancel {
                self.cancel_still();
            }
            return;
        }
        let Some(mut form) = self.still_form.take() else { return };
        let (mut start, mut close) = (false, false);
        egui::Window::new("Render still").collapsible(false).resizable(false).show(ctx, |ui| {
            egui::Grid::new("still-form").num_columns(2).show(ui, |ui| {
                ui.label("width");
                ui.add(egui::DragValue::new(&mut form.width).range(16..=16384).suffix(" px"));
                ui.end_row();
                ui.label("height");
                ui.add(egui::DragValue::new(&mut form.height).range(16..=16384).suffix(" px"));
                ui.end_row();
                ui.label("samples per pixel");
                ui.add(egui::DragValue::new(&mut form.samples).range(1..=65536));
                ui.end_row();
                ui.label("file (.png or .exr)");
                ui.add(egui::TextEdit::singleline(&mut form.path).desired_width(320.0));
                ui.end_row();
            });
            ui.horizontal(|ui| {
                start = ui.button("Render").clicked();
                close = ui.button("Close").clicked();
            });
        });
        if start {
            self.start_still(&form);
        }
        if !close && self.still.is_none() {
            self.still_form = Some(form);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn durations_read_as_seconds_then_minutes() {
        assert_eq!(super::duration_text(4.4), "4 s");
        assert_eq!(super::duration_text(59.6), "1 min 0 s");
        assert_eq!(super::duration_text(185.0), "3 min 5 s");
    }
}
