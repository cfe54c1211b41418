//! The eframe application around a [`Workbench`]: its settings restored and saved, and the
//! native window.

use std::path::PathBuf;

use super::{Settings, Workbench};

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
