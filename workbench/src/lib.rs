//! The `freeform` program: its command-line subcommands and (with its own issue) the
//! workbench window.
//!
//! - [`render_cmd`]: `freeform render`, a still image of a scene.
//! - [`trace_cmd`]: `freeform trace`, exact ray queries for measuring.
//! - [`bench`]: `freeform bench`, speed against error, written as tables, CSV and plots.
//! - [`worker`]: `freeform worker`, a render worker for sessions (locally or over SSH).
//! - [`output`]: PNG and EXR writing.
//! - [`gui`]: the workbench window (`freeform`, `freeform gui [FILE]`).

pub mod bench;
pub mod gui;
pub mod output;
pub mod progress;
pub mod render_cmd;
pub mod trace_cmd;
pub mod worker;

use std::path::Path;

use anyhow::Context;
use renderer::scene::Scene;

/// Loads a scene or model file, or the built-in default scene when `path` is `None`;
/// warnings go to stderr.
pub fn load_scene(path: Option<&Path>) -> anyhow::Result<Scene> {
    let Some(path) = path else {
        return Ok(import::default_scene());
    };
    let loaded = import::load(path).with_context(|| format!("cannot load {}", path.display()))?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    Ok(loaded.scene)
}
