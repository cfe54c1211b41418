//! The `freeform` program: its command-line subcommands and (with its own issue) the
//! workbench window.
//!
//! - [`render_cmd`]: `freeform render`, a still image of a scene.
//! - [`trace_cmd`]: `freeform trace`, exact ray queries for measuring.
//! - [`bench`]: `freeform bench`, speed against error, written as tables, CSV and plots.
//! - [`worker`]: `freeform worker`, a render worker for sessions (locally or over SSH).
//! - [`output`]: PNG and EXR writing.
//! - [`gui`]: the workbench window (`freeform`, `freeform gui [FILE]`).

pub mod analysis_args;
pub mod bench;
pub mod btf_cmd;
pub mod check_cmd;
pub mod gui;
pub mod import_cmd;
pub mod output;
pub mod progress;
pub mod render_cmd;
pub mod trace_cmd;
pub mod worker;

use std::path::Path;

use anyhow::Context;
use renderer::scene::Scene;

/// How the command line loads models: the IGES tolerance and the model cache.
#[derive(clap::Args, Debug, Clone)]
pub struct ModelArgs {
    /// Tolerance of what IGES import fits (ruled surfaces, surfaces of revolution, trim
    /// curves), relative to the model's bounding-box diagonal. Surfaces are exact.
    #[arg(long, default_value_t = 1e-4, value_parser = positive)]
    pub tolerance: f64,
    /// The paper's conversion, for comparison: every IGES surface fitted by bicubic Bézier
    /// patches within TOL (relative to the diagonal) instead of traced exactly.
    #[arg(long, value_name = "TOL", value_parser = positive)]
    pub bicubic: Option<f64>,
    /// Convert IGES files again instead of reading (and writing) the model cache in
    /// $FREEFORM_CACHE_DIR, $XDG_CACHE_HOME/freeform or ~/.cache/freeform.
    #[arg(long)]
    pub no_cache: bool,
}

impl Default for ModelArgs {
    fn default() -> Self {
        Self { tolerance: 1e-4, bicubic: None, no_cache: false }
    }
}

impl ModelArgs {
    pub fn options(&self) -> import::LoadOptions {
        let cache_dir = if self.no_cache { None } else { import::cache::default_dir() };
        match self.bicubic {
            Some(tolerance) => import::LoadOptions {
                tolerance,
                conversion: import::iges::Conversion::Bicubic,
                cache_dir,
                ..Default::default()
            },
            None => import::LoadOptions {
                tolerance: self.tolerance,
                conversion: import::iges::Conversion::Exact,
                cache_dir,
                ..Default::default()
            },
        }
    }
}

/// Standard output closed by its reader (`freeform trace ... | head`): the command ends
/// quietly with the shell's status for it (128 + SIGPIPE).
#[derive(Debug)]
pub struct BrokenPipe;

impl std::fmt::Display for BrokenPipe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("standard output was closed")
    }
}

impl std::error::Error for BrokenPipe {}

/// Writes `text` to standard output, every error checked: a closed pipe is [`BrokenPipe`],
/// anything else (a full disk) an error saying so.
pub fn print_out(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(BrokenPipe.into()),
        Err(e) => Err(anyhow::anyhow!("cannot write to standard output: {e}")),
    }
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a positive number")),
    }
}

/// Loads a scene or model file, or the built-in default scene when `path` is `None`;
/// warnings (and an IGES file's conversion report) go to stderr.
pub fn load_scene(path: Option<&Path>) -> anyhow::Result<Scene> {
    load_scene_with(path, &ModelArgs::default())
}

/// [`load_scene`] with the command line's model options.
/// `scene`'s traceable form through the build cache (none with `--no-cache`); what the cache
/// did is printed to standard error.
pub fn trace_scene(scene: &Scene, model: &ModelArgs) -> anyhow::Result<renderer::trace_scene::TraceScene> {
    let mut notes = Vec::new();
    let ts = import::cache::trace_scene(scene, model.options().cache_dir.as_deref(), &mut notes);
    for n in &notes {
        eprintln!("note: {n}");
    }
    Ok(ts?)
}

pub fn load_scene_with(path: Option<&Path>, model: &ModelArgs) -> anyhow::Result<Scene> {
    let Some(path) = path else {
        return Ok(import::default_scene());
    };
    let loaded =
        import::load_with(path, &model.options()).with_context(|| format!("cannot load {}", path.display()))?;
    if let Some(r) = &loaded.report {
        eprintln!("{}: {r}", path.display());
    }
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    // A scene the workbench saved: its parts and variant as the workbench shows them.
    Ok(match &loaded.scene_file {
        Some(x) if !x.parts.is_empty() || x.variant.is_some() => {
            let mut doc = gui::doc::Document::new(loaded.scene, Some(path.to_path_buf()), Vec::new());
            doc.apply_saved(x);
            for w in &doc.warnings {
                eprintln!("warning: {w}");
            }
            doc.compose()
        }
        _ => loaded.scene,
    })
}
