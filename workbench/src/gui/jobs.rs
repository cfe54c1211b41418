//! Long work off the UI thread: importing a file and building the `TraceScene`. One job runs at
//! a time on its own thread; the UI polls it every frame and never waits. Cancelling drops the
//! job: the UI carries on at once, and the thread's result, when it comes, is thrown away.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::Instant;

use renderer::scene::{Environment, Scene};
use renderer::trace_scene::{GeometrySettings, TraceScene};

use super::doc::Document;

/// What a finished job hands back.
pub enum Output {
    /// A model or scene file, imported (with the edits a saved scene holds) and built.
    Opened { doc: Box<Document>, trace: TraceScene },
    /// An environment map for the current scene.
    Environment { path: PathBuf, env: Environment, warnings: Vec<String> },
    /// The document's scene after a geometry edit (visibility, a moved part), built.
    Rebuilt { scene: Box<Scene>, trace: TraceScene },
}

pub struct Job {
    pub label: String,
    pub started: Instant,
    /// What the job is doing now (stages of an import and build; empty for other jobs).
    pub progress: import::progress::Progress,
    /// It loads a model or scene file (the scene on show pauses meanwhile).
    pub loads: bool,
    cancel: Arc<AtomicBool>,
    rx: Receiver<Result<Output, String>>,
}

impl Job {
    /// Runs `work` on its own thread (it may watch the flag for a cancel); `loads`: it loads a
    /// file, and the scene on show pauses meanwhile.
    pub fn spawn(
        label: String,
        loads: bool,
        work: impl FnOnce(&AtomicBool) -> Result<Output, String> + Send + 'static,
    ) -> Job {
        let (tx, rx) = channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = cancel.clone();
        let spawned = std::thread::Builder::new().name("workbench-job".into()).spawn(move || {
            let r = work(&flag);
            if !flag.load(Ordering::Acquire) {
                let _ = tx.send(r);
            }
        });
        let job = Job { label, started: Instant::now(), progress: Default::default(), loads, cancel, rx };
        if let Err(e) = spawned {
            // No thread: the job reports the failure at the next poll.
            let (tx, rx) = channel();
            let _ = tx.send(Err(format!("cannot start a thread: {e}")));
            return Job { rx, ..job };
        }
        job
    }

    /// Imports `path` (by its extension, as `import::load` does; IGES through the converted-model
    /// cache) and builds it.
    pub fn open(path: PathBuf, opts: import::LoadOptions) -> Job {
        let label = format!("opening {}", path.display());
        let progress = import::progress::Progress::new();
        let opts = import::LoadOptions { progress: progress.clone(), ..opts };
        let job = Job::spawn(label, true, move |cancel| {
            let loaded = import::load_with(&path, &opts).map_err(|e| e.to_string())?;
            if cancel.load(Ordering::Acquire) {
                return Err("cancelled".into());
            }
            let mut doc = Document::new(loaded.scene, Some(path), loaded.warnings);
            doc.units = loaded.report.as_ref().map(|r| r.units.to_lowercase());
            doc.report = loaded.report.map(|r| r.to_string());
            if let Some(x) = &loaded.scene_file {
                doc.apply_saved(x);
            }
            // The composed scene's build: its material slots are the document's (a part and
            // the loaded slot each), which the loaded scene's need not be (the exterior scene's
            // hood was shaded as glass).
            let composed = doc.compose();
            let scene = &composed;
            opts.progress
                .stage(format!("building {} patches: split, trims, BVH (or the build cache)", scene.patches.len()), 0);
            let trace = import::cache::trace_scene(scene, opts.cache_dir.as_deref(), &mut doc.warnings)
                .map_err(|e| e.to_string())?;
            Ok(Output::Opened { doc: Box::new(doc), trace })
        });
        Job { progress, ..job }
    }

    /// Loads an HDR (.hdr) or OpenEXR (.exr) lat-long map with `samples` light samples.
    pub fn environment(path: PathBuf, samples: u32) -> Job {
        let label = format!("loading {}", path.display());
        Job::spawn(label, false, move |_| {
            let (map, warnings) = import::envmap::load_envmap(&path).map_err(|e| e.to_string())?;
            Ok(Output::Environment { path, env: Environment::new(map, samples.max(1)), warnings })
        })
    }

    /// Builds the `TraceScene` of an edited scene.
    pub fn rebuild(scene: Scene) -> Job {
        Job::spawn("building the scene".into(), false, move |_| {
            scene.validate().map_err(|e| e.to_string())?;
            let trace = TraceScene::try_build(&scene, &GeometrySettings::default()).map_err(|e| e.to_string())?;
            Ok(Output::Rebuilt { scene: Box::new(scene), trace })
        })
    }

    /// The result, once there is one (`Some(Err)` also when the thread died).
    pub fn poll(&self) -> Option<Result<Output, String>> {
        match self.rx.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err(format!("{} stopped without a result", self.label))),
        }
    }

    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Release);
    }
}
