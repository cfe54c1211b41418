//! The eframe application around a [`Workbench`]: its settings restored and saved, and the
//! native window.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use super::{Settings, Workbench};

/// The eframe application around a [`Workbench`].
pub struct App {
    pub wb: Workbench,
    failure: Failure,
}

const SETTINGS_KEY: &str = "freeform-workbench";

impl App {
    pub fn new(cc: &eframe::CreationContext<'_>, open: Option<PathBuf>, failure: Failure) -> App {
        let settings = cc.storage.and_then(|s| eframe::get_value::<Settings>(s, SETTINGS_KEY)).unwrap_or_default();
        let given = open.is_some();
        let mut wb = Workbench::new(settings, open);
        wb.exit_if_open_fails = given && wb.job.is_some();
        App { wb, failure }
    }
}

/// Why the window closed without opening the command line's file.
type Failure = Arc<Mutex<Option<String>>>;

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.wb.ui(ui);
        if let Some(e) = self.wb.failed_to_start.take() {
            *self.failure.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, SETTINGS_KEY, &self.wb.settings);
    }
}

/// Opens the window (on `file`, or the default scene) and runs until it is closed. A `file`
/// that cannot be opened is an error: at once if it cannot be read, else when its loading
/// fails (the window then closes).
pub fn run(file: Option<PathBuf>) -> anyhow::Result<()> {
    if let Some(f) = &file {
        std::fs::File::open(f).map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
    }
    let failure = Failure::default();
    let failed = failure.clone();
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Freeform Workbench")
            .with_inner_size([1280.0, 800.0])
            .with_drag_and_drop(true),
        ..eframe::NativeOptions::default()
    };
    eframe::run_native("Freeform Workbench", options, Box::new(move |cc| Ok(Box::new(App::new(cc, file, failed)))))
        .map_err(|e| {
            anyhow::anyhow!(
                "cannot open the workbench window: {e} (without a display, `freeform render` writes an image)"
            )
        })?;
    match failure.lock().unwrap_or_else(|p| p.into_inner()).take() {
        Some(e) => Err(anyhow::anyhow!(e)),
        None => Ok(()),
    }
}
