//! What the workbench keeps between runs (through eframe's storage), and what follows from it:
//! the import options and the tone map.

use std::path::{Path, PathBuf};

use renderer::tonemap::{Operator, ToneMap};
use serde::{Deserialize, Serialize};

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

impl Tone {
    pub const ALL: [Tone; 5] = [Tone::Auto, Tone::Linear, Tone::Logarithmic, Tone::Reinhard, Tone::Filmic];

    /// Its name in a scene file's `[view] tone` ([`import::scene_file::TONES`], in this order).
    pub fn name(self) -> &'static str {
        import::scene_file::TONES[self as usize]
    }

    pub fn from_name(name: &str) -> Option<Tone> {
        Tone::ALL.into_iter().find(|t| t.name() == name)
    }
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
    /// Frames per second the view holds while it moves (the preview's resolution follows).
    pub target_fps: f32,
    /// Seconds a move to a bookmark takes.
    pub transition_seconds: f32,
    pub turntable_degrees_per_second: f32,
    /// Interleaved light samples with the discontinuity buffer over blocks of 3x3 or 5x5
    /// pixels; 0: off.
    pub interleave: u32,
    /// With interleaving: camera rays per sample on pixels at a discontinuity.
    pub edge_rays: u32,
    /// What the passes are traced with once the view rests (View menu): a choice for this
    /// run, not kept, so the workbench always opens on the interactive direct mode.
    #[serde(skip)]
    pub integrator: renderer::integrator::Integrator,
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
            target_fps: 15.0,
            transition_seconds: 1.5,
            turntable_degrees_per_second: 15.0,
            interleave: 0,
            edge_rays: 2,
            integrator: renderer::integrator::Integrator::Direct,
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
            Some(tolerance) => import::LoadOptions {
                tolerance,
                conversion: import::iges::Conversion::Bicubic,
                cache_dir,
                ..Default::default()
            },
            None => import::LoadOptions { cache_dir, ..import::LoadOptions::default() },
        }
    }

    /// The time a frame may take while the view moves (an unusable setting: 15 fps).
    pub fn frame_time(&self) -> std::time::Duration {
        let fps =
            if self.target_fps.is_finite() && self.target_fps > 0.0 { self.target_fps.clamp(1.0, 120.0) } else { 15.0 };
        std::time::Duration::from_secs_f64(1.0 / fps as f64)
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
