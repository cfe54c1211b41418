//! File dialogs (rfd), each on a thread of its own so that the UI never waits for one.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, TryRecvError, channel};

/// What a dialog asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DialogKind {
    /// A model or scene to open.
    Open,
    /// An environment map to light the scene with.
    Environment,
    /// Where to write the converged image.
    Screenshot,
    /// Where to save the scene file.
    SaveScene,
}

/// A file dialog running on its own thread.
pub struct Dialog {
    kind: DialogKind,
    answer: Receiver<Option<PathBuf>>,
    started: std::time::Instant,
}

/// An answer sooner than this came from no dialog at all (no desktop portal or zenity), not
/// from a person who cancelled one.
pub const NO_DIALOG_SECONDS: f64 = 0.3;

/// The first `freeform-NNN.png` in `dir` that does not exist yet.
pub fn next_screenshot_path(dir: &std::path::Path) -> PathBuf {
    next_free_path(dir, "freeform", "png")
}

/// The first `STEM-NNN.EXT` in `dir` that does not exist yet.
pub fn next_free_path(dir: &std::path::Path, stem: &str, ext: &str) -> PathBuf {
    (1..1000)
        .map(|n| dir.join(format!("{stem}-{n:03}.{ext}")))
        .find(|p| !p.exists())
        .unwrap_or_else(|| dir.join(format!("{stem}.{ext}")))
}

/// Where screenshots go without a dialog: `~/Pictures` if it exists, else [`home_dir`].
pub fn screenshot_dir() -> PathBuf {
    let home = home_dir();
    if home.join("Pictures").is_dir() { home.join("Pictures") } else { home }
}

/// The home folder, else the working directory.
pub fn home_dir() -> PathBuf {
    let home = std::env::var_os("HOME").filter(|h| !h.is_empty()).map(PathBuf::from);
    home.filter(|h| h.is_dir()).unwrap_or_else(|| PathBuf::from("."))
}

impl Dialog {
    /// Opens dialog `kind` in `dir`; `None` when no thread can be started for it.
    pub fn start(kind: DialogKind, dir: Option<PathBuf>) -> Option<Dialog> {
        let (tx, answer) = channel();
        let spawned = std::thread::Builder::new().name("file-dialog".into()).spawn(move || {
            let mut d = rfd::FileDialog::new();
            if let Some(dir) = dir {
                d = d.set_directory(dir);
            }
            let r = match kind {
                DialogKind::Open => d
                    .add_filter("models, scenes and maps", super::browser::extensions(kind))
                    .add_filter("all files", &["*"])
                    .pick_file(),
                DialogKind::Environment => {
                    d.add_filter("environment maps", super::browser::extensions(kind)).pick_file()
                }
                DialogKind::Screenshot => d
                    .add_filter("PNG", &["png"])
                    .add_filter("OpenEXR", &["exr"])
                    .set_file_name("freeform.png")
                    .save_file(),
                DialogKind::SaveScene => d.add_filter("scene files", &["toml"]).set_file_name("scene.toml").save_file(),
            };
            let _ = tx.send(r);
        });
        spawned.ok().map(|_| Dialog { kind, answer, started: std::time::Instant::now() })
    }

    /// True if the answer came too soon for anyone to have seen a dialog.
    pub fn was_not_shown(&self) -> bool {
        self.started.elapsed().as_secs_f64() < NO_DIALOG_SECONDS
    }

    /// The user's answer once given (`None` inside: no file chosen, or the dialog died).
    pub fn poll(&self) -> Option<(DialogKind, Option<PathBuf>)> {
        match self.answer.try_recv() {
            Ok(r) => Some((self.kind, r)),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some((self.kind, None)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screenshots_without_a_dialog_take_the_next_free_number() {
        let dir = std::env::temp_dir().join(format!("freeform-shots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        assert_eq!(next_screenshot_path(&dir), dir.join("freeform-001.png"));
        for n in [1, 2, 4] {
            std::fs::write(dir.join(format!("freeform-{n:03}.png")), b"").expect("write");
        }
        assert_eq!(next_screenshot_path(&dir), dir.join("freeform-003.png"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
