//! The render session: progressive, interruptible rendering on the session's own threads and
//! on worker processes (paper sections 4.2 and 6).
//!
//! - [`RenderSession`] owns an immutable snapshot of the scene (`Arc<TraceScene>` and
//!   `Arc<Scene>`), the camera and [`SessionSettings`]; it takes [`Command`]s over a crossbeam
//!   channel. Every command starts a new *generation*: tiles of older generations are skipped
//!   or dropped, so a change costs at most the tiles already being traced.
//! - While nothing changes, passes of samples accumulate into the film ([`film::FilmView`],
//!   readable at any time with [`RenderSession::film`]); after a change a coarse preview,
//!   sized to the target frame time, comes first.
//! - Work goes out as tiles ([`job::Job`]) to workers, each keeping a few in flight: the local
//!   rayon pool counts as one worker, and each [`WorkerCommand`] starts a process speaking the
//!   [`protocol`] (`freeform worker`, possibly through `ssh`). A worker that exits, stalls or
//!   sends garbage is dropped with a logged reason, and its tiles are traced elsewhere.
//! - Random numbers depend only on (pixel, sample index), and every tile's passes are added in
//!   pass order, so the image is bit-identical for any number of threads and workers.

mod coordinator;
mod faults;
pub mod film;
pub mod job;
pub mod protocol;
mod queue;
pub mod serve;
mod stats;
pub mod wire;
pub mod worker_pool;

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam::channel::{Sender, unbounded};

use crate::camera::Camera;
use crate::scene::{Scene, Shading};
use crate::trace_scene::TraceScene;

pub use film::FilmView;
pub use job::SessionSettings;
pub use protocol::PROTOCOL_VERSION;
pub use worker_pool::WorkerCommand;

#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error("cannot start the worker `{command}`: {reason}")]
    Spawn { command: String, reason: String },
    #[error("bad worker command: {0}")]
    BadCommand(String),
    #[error("cannot build the thread pool: {0}")]
    Pool(String),
    #[error("the session has no workers: give it local threads or worker commands")]
    NoWorkers,
    #[error("the session thread has stopped")]
    Stopped,
    #[error("interleaved sampling takes blocks of 3 or 5 pixels (0: off), not {0}")]
    BadInterleave(u32),
}

/// How a session runs: where tiles are traced and how patient it is.
#[derive(Clone, Debug)]
pub struct SessionConfig {
    /// Threads of the session's own pool; 0: trace only on worker processes.
    pub local_threads: usize,
    pub workers: Vec<WorkerCommand>,
    /// Tiles each worker keeps in flight (at least twice its threads).
    pub tiles_in_flight: usize,
    /// A worker with tiles in flight that says nothing for this long is dropped.
    pub stall_timeout: Duration,
    /// How long a worker may take to start and build the scene.
    pub upload_timeout: Duration,
    /// The preview after a change (the frame shown while the view moves) aims to take about
    /// this long.
    pub target_frame_time: Duration,
    /// Also print the log to stderr.
    pub echo_log: bool,
}

impl Default for SessionConfig {
    fn default() -> Self {
        Self {
            local_threads: rayon::current_num_threads(),
            workers: Vec::new(),
            tiles_in_flight: 4,
            stall_timeout: Duration::from_secs(30),
            upload_timeout: Duration::from_secs(300),
            target_frame_time: Duration::from_secs_f64(1.0 / 15.0),
            echo_log: false,
        }
    }
}

/// A change to what is rendered.
#[derive(Clone)]
pub enum Command {
    Camera(Camera),
    Settings(SessionSettings),
    /// A new scene snapshot (the caller builds the `TraceScene`, off the UI thread).
    Scene(Arc<Scene>, Arc<TraceScene>),
    /// New shading on the geometry in use: nothing is built, and workers get the shading alone.
    Shading(Arc<Shading>),
    Stop,
}

/// One worker's share, as the statistics report it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WorkerStats {
    pub label: String,
    pub alive: bool,
    pub threads: u32,
    /// Tiles it may have in flight.
    pub capacity: usize,
    pub in_flight: usize,
    pub tiles: u64,
    pub samples: u64,
    /// Primary samples per second of time with tiles in flight.
    pub samples_per_second: f64,
    pub bytes_sent: u64,
    pub bytes_received: u64,
    /// Seconds the worker took to build the current scene.
    pub scene_build_seconds: Option<f64>,
    /// Why it was dropped.
    pub dropped: Option<String>,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct SessionStats {
    pub generation: u64,
    /// Whole-image passes per second in this generation.
    pub frames_per_second: f64,
    /// Primary rays (samples) per second in this generation.
    pub rays_per_second: f64,
    pub samples_per_pixel: u32,
    pub tiles_in_flight: usize,
    /// Tiles accumulated in this generation.
    pub tiles_done: u64,
    /// Tiles traced for a superseded generation and dropped, over the session's life.
    pub stale_tiles: u64,
    /// Tiles handed out again after their worker was dropped.
    pub retraced_tiles: u64,
    pub converged: bool,
    /// No new tiles are handed out ([`RenderSession::pause`]).
    pub paused: bool,
    /// Seconds from the start of this generation to convergence.
    pub converge_seconds: Option<f64>,
    /// This generation's preview: pixels per side of its blocks (the film shown is
    /// `1 / stride` of the resolution in each direction until the passes land)...
    pub preview_stride: Option<u32>,
    /// ... and the seconds from the generation's start until it was whole on show.
    pub preview_seconds: Option<f64>,
    pub workers: Vec<WorkerStats>,
}

impl SessionStats {
    pub fn workers_alive(&self) -> usize {
        self.workers.iter().filter(|w| w.alive).count()
    }
}

pub(crate) struct Shared {
    film: film::SharedFilm,
    stats: Mutex<SessionStats>,
    log: Mutex<Vec<String>>,
    /// The newest generation asked for; tiles of older ones are skipped.
    generation: Arc<AtomicU64>,
    /// No new tiles go out while set (those in flight still land).
    paused: AtomicBool,
    echo_log: bool,
}

impl Shared {
    fn log(&self, line: String) {
        if self.echo_log {
            eprintln!("session: {line}");
        }
        self.log.lock().unwrap_or_else(|e| e.into_inner()).push(line);
    }
}

pub(crate) struct Msg {
    generation: u64,
    command: Command,
}

/// A running render session; dropping it stops the session and its workers.
pub struct RenderSession {
    commands: Sender<Msg>,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for RenderSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RenderSession").field("generation", &self.generation()).finish()
    }
}

impl RenderSession {
    /// Starts the session thread, the local pool and the worker processes, and begins
    /// rendering generation 1. A worker that cannot be started is an error; one that fails
    /// later is dropped and logged.
    pub fn start(
        scene: Arc<Scene>,
        trace: Arc<TraceScene>,
        camera: Camera,
        settings: SessionSettings,
        config: SessionConfig,
    ) -> Result<Self, SessionError> {
        if config.local_threads == 0 && config.workers.is_empty() {
            return Err(SessionError::NoWorkers);
        }
        if !crate::interleave::valid_block(settings.interleave) {
            return Err(SessionError::BadInterleave(settings.interleave));
        }
        let settings = settings.normalized();
        let shared = Arc::new(Shared {
            film: film::SharedFilm::new(settings.width, settings.height),
            stats: Mutex::new(SessionStats::default()),
            log: Mutex::new(Vec::new()),
            generation: Arc::new(AtomicU64::new(1)),
            paused: AtomicBool::new(false),
            echo_log: config.echo_log,
        });
        let (tx, rx) = unbounded();
        let c = coordinator::Coordinator::new(shared.clone(), rx, scene, trace, camera, settings, &config)?;
        let thread = std::thread::Builder::new()
            .name("render-session".into())
            .spawn(move || c.run())
            .map_err(|e| SessionError::Pool(e.to_string()))?;
        Ok(Self { commands: tx, shared, thread: Some(thread) })
    }

    /// Sends a change; returns its generation.
    pub fn send(&self, command: Command) -> Result<u64, SessionError> {
        let generation = self.shared.generation.fetch_add(1, Ordering::AcqRel) + 1;
        self.commands.send(Msg { generation, command }).map_err(|_| SessionError::Stopped)?;
        Ok(generation)
    }

    pub fn set_camera(&self, camera: Camera) -> Result<u64, SessionError> {
        self.send(Command::Camera(camera))
    }

    pub fn set_settings(&self, settings: SessionSettings) -> Result<u64, SessionError> {
        if !crate::interleave::valid_block(settings.interleave) {
            return Err(SessionError::BadInterleave(settings.interleave));
        }
        self.send(Command::Settings(settings.normalized()))
    }

    /// A new scene. `trace` must be built from `scene`'s geometry; passing the `TraceScene`
    /// already in use says that only the shading changed (materials, lights, environment,
    /// cutting planes, background), and workers are sent that alone: they keep what they built.
    pub fn set_scene(&self, scene: Arc<Scene>, trace: Arc<TraceScene>) -> Result<u64, SessionError> {
        self.send(Command::Scene(scene, trace))
    }

    /// New shading (materials, lights, environment, cutting planes, background) on the
    /// geometry in use.
    pub fn set_shading(&self, shading: Arc<Shading>) -> Result<u64, SessionError> {
        self.send(Command::Shading(shading))
    }

    /// Pauses (`true`) or resumes the rendering: while paused no new tiles are handed out,
    /// the tiles in flight land, and the film and its generation stay as they are (commands
    /// still apply: a resumed session renders the newest state). The workbench pauses the
    /// scene on show while a new one loads.
    pub fn pause(&self, paused: bool) {
        self.shared.paused.store(paused, Ordering::Release);
    }

    pub fn is_paused(&self) -> bool {
        self.shared.paused.load(Ordering::Acquire)
    }

    /// The newest generation asked for.
    pub fn generation(&self) -> u64 {
        self.shared.generation.load(Ordering::Acquire)
    }

    /// A copy of the film as it is now (never waits for tracing).
    pub fn film(&self) -> FilmView {
        self.shared.film.snapshot()
    }

    pub fn stats(&self) -> SessionStats {
        self.shared.stats.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Everything logged so far: workers joining, dropped (with the reason), refused.
    pub fn log(&self) -> Vec<String> {
        self.shared.log.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Waits up to `timeout` for the newest generation to converge.
    pub fn wait_converged(&self, timeout: Duration) -> Option<FilmView> {
        let g = self.generation();
        let (v, ok) = self.shared.film.wait_for(timeout, |v| v.generation == g && v.converged);
        ok.then_some(v)
    }

    /// Waits up to `timeout` until `done(film)` holds (for tests and benchmarks).
    pub fn wait_for(&self, timeout: Duration, done: impl Fn(&FilmView) -> bool) -> Option<FilmView> {
        let (v, ok) = self.shared.film.wait_for(timeout, done);
        ok.then_some(v)
    }

    /// Stops the session and its workers, waits for the session thread, and returns the
    /// final statistics.
    pub fn stop(mut self) -> SessionStats {
        self.shutdown();
        self.stats()
    }

    fn shutdown(&mut self) {
        let _ = self.commands.send(Msg { generation: self.generation(), command: Command::Stop });
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for RenderSession {
    fn drop(&mut self) {
        self.shutdown();
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::geometry::bezier_patch::BezierPatch;
    use crate::scene::ScenePatch;
    use crate::trace_scene::GeometrySettings;

    /// A bumpy bicubic patch over `[-1, 1]^2`.
    fn scene() -> (Arc<Scene>, Arc<TraceScene>, Camera) {
        let cp = std::array::from_fn(|k| {
            let (i, j) = ((k % 4) as f64, (k / 4) as f64);
            DVec3::new(i / 1.5 - 1.0, j / 1.5 - 1.0, if (k * 7) % 3 == 0 { 0.6 } else { 0.0 })
        });
        let s = Scene::from(crate::scene::Geometry {
            patches: vec![ScenePatch { patch: BezierPatch::new(cp).into(), material: 0 }],
            ..Default::default()
        });
        let ts = TraceScene::build(&s, &GeometrySettings::default());
        let cam = Camera::look_at(DVec3::new(0.5, -2.0, 2.5), DVec3::ZERO, DVec3::Z, 50.0);
        (Arc::new(s), Arc::new(ts), cam)
    }

    fn render(threads: usize, settings: SessionSettings) -> FilmView {
        render_from(threads, settings, scene().2)
    }

    fn render_from(threads: usize, settings: SessionSettings, cam: Camera) -> FilmView {
        let (s, ts, _) = scene();
        let config = SessionConfig { local_threads: threads, ..SessionConfig::default() };
        let session = RenderSession::start(s, ts, cam, settings, config).expect("start");
        let v = session.wait_converged(Duration::from_secs(60)).expect("converges");
        session.stop();
        v
    }

    #[test]
    fn the_image_does_not_depend_on_the_thread_count() {
        let settings = SessionSettings { samples_per_pass: 2, ..SessionSettings::new(40, 30, 6) };
        let a = render(1, settings);
        assert_eq!(a, render(2, settings));
        assert_eq!(a, render(3, settings));
        assert!(a.pixels.iter().any(|p| p.x > 0.2), "the patch is in view");
    }

    #[test]
    fn one_pass_matches_the_still_renderer_closely() {
        let (s, ts, cam) = scene();
        let rs = crate::render::RenderSettings { width: 40, height: 30, samples_per_pixel: 4 };
        let still = crate::render::render(&ts, &s, &cam, &rs, &|_, _| {});
        let v = render(2, SessionSettings { samples_per_pass: 4, ..SessionSettings::new(40, 30, 4) });
        let worst = still.pixels.iter().zip(&v.pixels).map(|(a, b)| (*a - *b).abs().max_element()).fold(0.0, f32::max);
        assert!(worst < 1e-5, "session and still differ by {worst}");
    }

    #[test]
    fn a_camera_change_drops_at_most_the_tiles_in_flight() {
        let (s, ts, cam) = scene();
        let settings = SessionSettings { samples_per_pass: 1, ..SessionSettings::new(96, 64, 24) };
        let config = SessionConfig { local_threads: 2, tiles_in_flight: 4, ..SessionConfig::default() };
        let session = RenderSession::start(s, ts, cam, settings, config).expect("start");
        while session.stats().tiles_done < 10 {
            std::thread::sleep(Duration::from_millis(2));
        }
        let cam2 = Camera { eye: cam.eye + DVec3::new(0.7, 0.0, 0.3), ..cam };
        let g = session.set_camera(cam2).expect("send");
        let v = session.wait_converged(Duration::from_secs(120)).expect("converges");
        assert_eq!(v.generation, g);
        let st = session.stop();
        let capacity: usize = st.workers.iter().map(|w| w.capacity).sum();
        assert!(st.stale_tiles as usize <= capacity, "{} stale tiles, {capacity} in flight at most", st.stale_tiles);
        assert_eq!(v.pixels, render_from(1, settings, cam2).pixels, "the new view, as if rendered afresh");
    }

    #[test]
    fn the_preview_lands_whole_and_the_passes_then_replace_it() {
        let (s, ts, cam) = scene();
        let settings = SessionSettings { samples_per_pass: 1, ..SessionSettings::new(96, 64, 3) };
        let config = SessionConfig { local_threads: 2, ..SessionConfig::default() };
        let session = RenderSession::start(s, ts, cam, settings, config).expect("start");
        let first = session.wait_for(Duration::from_secs(60), |v| v.preview_done).expect("a whole preview");
        // Before any measured rate the preview takes one point per 8 x 8 pixels.
        let (gw, gh) = crate::render::preview_grid(96, 64, 8);
        assert_eq!((gw, gh), (12, 8));
        assert!(first.pixels.iter().filter(|p| p.x > 0.05).count() > 100, "the patch shows in the preview");
        let v = session.wait_converged(Duration::from_secs(60)).expect("converges");
        let st = session.stop();
        assert!(v.preview_done && st.preview_seconds.is_some(), "{st:?}");
        assert_eq!(st.preview_stride, Some(8));
        let plain = render(1, SessionSettings { preview: false, ..settings });
        assert_eq!(v.pixels, plain.pixels, "no trace of the preview in the converged image");
    }

    #[test]
    fn preview_tiles_cover_the_image_once_whatever_the_stride() {
        for stride in 1..=crate::render::TILE {
            let (w, h) = (203, 97);
            let (gw, gh) = crate::render::preview_grid(w, h, stride);
            let mut seen = vec![0u8; (gw * gh) as usize];
            for t in 0..crate::render::preview_tile_count(w, h, stride) {
                let (xs, ys) = crate::render::preview_points(crate::render::preview_tile_rect(t, w, h, stride), stride);
                assert!(xs.len() <= 16 && ys.len() <= 16);
                for y in ys {
                    for x in xs.clone() {
                        seen[(y * gw + x) as usize] += 1;
                    }
                }
            }
            assert!(seen.iter().all(|&n| n == 1), "stride {stride}");
        }
    }

    #[test]
    fn a_paused_session_hands_out_no_tiles_until_it_resumes() {
        let (s, ts, cam) = scene();
        let settings = SessionSettings { samples_per_pass: 1, ..SessionSettings::new(96, 64, 64) };
        let config = SessionConfig { local_threads: 2, tiles_in_flight: 4, ..SessionConfig::default() };
        let session = RenderSession::start(s, ts, cam, settings, config).expect("start");
        let until = |what: &str, done: &dyn Fn(&SessionStats) -> bool| {
            for _ in 0..30_000 {
                if done(&session.stats()) {
                    return session.stats();
                }
                std::thread::sleep(Duration::from_millis(2));
            }
            panic!("gave up waiting for {what}: {:?}", session.stats());
        };
        until("a few tiles", &|st| st.tiles_done >= 4);
        session.pause(true);
        // The tiles in flight land; then nothing more while paused.
        let held = until("the tiles in flight", &|st| st.paused && st.tiles_in_flight == 0);
        assert!(!held.converged, "64 passes of a 96 x 64 film are not done yet");
        let film = session.film();
        std::thread::sleep(Duration::from_millis(300));
        let still = session.stats();
        assert_eq!((still.tiles_done, still.generation), (held.tiles_done, held.generation), "no pass landed");
        assert_eq!(session.film().samples_per_pixel, film.samples_per_pixel);
        assert!(session.is_paused());
        session.pause(false);
        let v = session.wait_converged(Duration::from_secs(120)).expect("converges once resumed");
        assert_eq!(v.generation, held.generation, "the same generation goes on");
        assert_eq!(v.pixels, render(1, settings).pixels, "and ends as if never paused");
    }
}
