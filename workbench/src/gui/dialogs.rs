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
}

/// A file dialog running on its own thread.
pub struct Dialog {
    kind: DialogKind,
    answer: Receiver<Option<PathBuf>>,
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
                    .add_filter("models and scenes", &["igs", "iges", "toml", "obj", "txt", "bez"])
                    .add_filter("all files", &["*"])
                    .pick_file(),
                DialogKind::Environment => d.add_filter("environment maps", &["hdr", "exr"]).pick_file(),
                DialogKind::Screenshot => d
                    .add_filter("PNG", &["png"])
                    .add_filter("OpenEXR", &["exr"])
                    .set_file_name("freeform.png")
                    .save_file(),
            };
            let _ = tx.send(r);
        });
        spawned.ok().map(|_| Dialog { kind, answer })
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
