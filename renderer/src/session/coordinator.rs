//! The session thread: applies commands (each starts a generation), hands tiles to workers
//! with dynamic load balancing (every worker keeps a few tiles in flight and gets the next
//! job as soon as one comes back), accumulates results, and drops failing workers.

use std::collections::{HashMap, VecDeque};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use crossbeam::channel::{Receiver, Sender, select, unbounded};

use crate::camera::Camera;
use crate::material::btf::Btf;
use crate::scene::{Scene, Shading};
use crate::trace_scene::TraceScene;

use super::film::Accumulator;
use super::job::{FrameSpec, GenContext, Job, JobKind, SessionSettings};
use super::protocol::{FromWorker, PROTOCOL_VERSION, ToWorker, shading_hash};
use super::queue::Queue;
use super::wire::content_hash;
use super::worker_pool::{Event, LocalPool, RemoteLink};
use super::{Command, Msg, SessionConfig, SessionError, Shared, WorkerStats};
use crate::codec::{encode_scene, encode_shading};

pub(super) enum Kind {
    Local(LocalPool),
    Remote(RemoteLink),
}

#[derive(PartialEq)]
pub(super) enum State {
    /// Waiting for the hello (remote) or the scene to be built.
    Starting,
    Ready,
    Dead,
}

pub(super) struct Slot {
    pub(super) kind: Kind,
    pub(super) state: State,
    pub(super) in_flight: HashMap<Job, Instant>,
    /// The scene hash the worker has built.
    pub(super) scene_ready: Option<u64>,
    /// The hello has been exchanged (always, for the local pool).
    pub(super) hello_done: bool,
    /// When it was last asked to do something long (start, build a scene).
    pub(super) waiting_since: Instant,
    pub(super) last_heard: Instant,
    pub(super) busy_since: Option<Instant>,
    pub(super) busy: Duration,
    pub(super) stats: WorkerStats,
}

pub(crate) struct Coordinator {
    pub(super) shared: Arc<Shared>,
    pub(super) commands: Receiver<Msg>,
    pub(super) events_tx: Sender<Event>,
    pub(super) events: Receiver<Event>,
    pub(super) slots: Vec<Slot>,
    pub(super) config: SessionConfig,
    pub(super) scene_hash: u64,
    /// The last whole scene sent (its hash names its geometry: [`Coordinator::geometry_hash`]).
    pub(super) scene_frame: Option<Arc<Vec<u8>>>,
    pub(super) geometry_hash: u64,
    /// Shading sent since, on that geometry: a worker that joins gets both.
    pub(super) shading_frame: Option<Arc<Vec<u8>>>,
    /// The BTFs of `scene_frame`'s scene.
    sent_btfs: Vec<Arc<Btf>>,
    pub(super) ctx: Arc<GenContext>,
    pub(super) frame_msg: Arc<Vec<u8>>,
    pub(super) acc: Accumulator,
    pub(super) queue: Queue,
    pub(super) gen_start: Instant,
    pub(super) gen_samples: u64,
    pub(super) converge_seconds: Option<f64>,
    pub(super) stale_tiles: u64,
    pub(super) retraced_tiles: u64,
    pub(super) tiles_done: u64,
    /// Preview points per second over all workers, a running mean over the last previews
    /// (it sizes the next one).
    pub(super) preview_rate: Option<f64>,
    pub(super) preview_samples: u64,
    /// Seconds from the start of this generation to its whole preview.
    pub(super) preview_seconds: Option<f64>,
    pub(super) last_stats: Instant,
}

fn frame_message(scene_hash: u64, spec: FrameSpec) -> Arc<Vec<u8>> {
    Arc::new(ToWorker::Frame { scene_hash, spec }.encode())
}

impl Coordinator {
    pub fn new(
        shared: Arc<Shared>,
        commands: Receiver<Msg>,
        scene: Arc<Scene>,
        trace: Arc<TraceScene>,
        camera: Camera,
        settings: SessionSettings,
        config: &SessionConfig,
    ) -> Result<Self, SessionError> {
        let (events_tx, events) = unbounded();
        let now = Instant::now();
        let slot = |kind, label: String, threads: u32, capacity: usize| Slot {
            kind,
            state: State::Starting,
            in_flight: HashMap::new(),
            scene_ready: None,
            hello_done: false,
            waiting_since: now,
            last_heard: now,
            busy_since: None,
            busy: Duration::ZERO,
            stats: WorkerStats { label, alive: true, threads, capacity, ..Default::default() },
        };
        let mut slots = Vec::new();
        if config.local_threads > 0 {
            let n = config.local_threads;
            let cap = config.tiles_in_flight.max(2 * n);
            let mut s = slot(Kind::Local(LocalPool::new(n)?), format!("local ({n} threads)"), n as u32, cap);
            s.state = State::Ready;
            slots.push(s);
        }
        let hello = Arc::new(ToWorker::Hello { version: PROTOCOL_VERSION }.encode());
        for cmd in &config.workers {
            let link = RemoteLink::spawn(slots.len(), cmd, events_tx.clone())?;
            link.send(hello.clone());
            slots.push(slot(Kind::Remote(link), cmd.label(), 0, config.tiles_in_flight));
        }
        let generation = shared.generation.load(Ordering::Acquire);
        let spec = FrameSpec { generation, camera, settings };
        let scene_frame = None;
        let ctx = Arc::new(GenContext::new(spec, trace, scene));
        let acc = Accumulator::new(settings, generation);
        acc.begin(&shared.film);
        let mut c = Self {
            shared,
            commands,
            events_tx,
            events,
            slots,
            config: config.clone(),
            scene_hash: 0,
            scene_frame,
            geometry_hash: 0,
            shading_frame: None,
            sent_btfs: Vec::new(),
            frame_msg: Arc::new(Vec::new()),
            ctx,
            acc,
            queue: Queue { retry: VecDeque::new(), generation, preview: None, phase: 0, tile: 0 },
            gen_start: now,
            gen_samples: 0,
            converge_seconds: None,
            stale_tiles: 0,
            retraced_tiles: 0,
            tiles_done: 0,
            preview_rate: None,
            preview_samples: 0,
            preview_seconds: None,
            last_stats: now,
        };
        c.encode_scene(false);
        c.frame_msg = frame_message(c.scene_hash, spec);
        c.queue.preview = c.preview_stride();
        Ok(c)
    }

    /// The scene for remote workers: whole, or with `same_geometry` (the same `TraceScene`, so
    /// the same geometry) its shading alone, which workers apply to what they have built.
    /// Returns the message to send.
    fn encode_scene(&mut self, same_geometry: bool) -> Option<Arc<Vec<u8>>> {
        if !self.slots.iter().any(|s| matches!(s.kind, Kind::Remote(_))) {
            return None;
        }
        if same_geometry && self.scene_frame.is_some() {
            // The BTFs of the last whole scene, which every worker has, are not sent again.
            let shading = &self.ctx.scene.shading;
            let keep_btfs = shading.btfs.len() == self.sent_btfs.len()
                && shading.btfs.iter().zip(&self.sent_btfs).all(|(a, b)| Arc::ptr_eq(a, b));
            let bytes = if keep_btfs {
                encode_shading(&Shading { btfs: Vec::new(), ..shading.clone() })
            } else {
                encode_shading(shading)
            };
            self.scene_hash = shading_hash(self.geometry_hash, keep_btfs, &bytes);
            let (hash, geometry) = (self.scene_hash, self.geometry_hash);
            let f = Arc::new(ToWorker::Shading { hash, geometry, keep_btfs, bytes }.encode());
            self.shading_frame = Some(f.clone());
            return Some(f);
        }
        let bytes = encode_scene(&self.ctx.scene);
        self.scene_hash = content_hash(&bytes);
        self.geometry_hash = self.scene_hash;
        let geometry = self.ctx.trace.settings;
        let f = Arc::new(ToWorker::Scene { hash: self.scene_hash, geometry, bytes }.encode());
        (self.scene_frame, self.shading_frame) = (Some(f.clone()), None);
        self.sent_btfs = self.ctx.scene.shading.btfs.clone();
        Some(f)
    }

    /// The preview's block size: one point per `stride x stride` pixels, so that the whole
    /// preview takes about the target frame time at the rate the last previews ran at.
    fn preview_stride(&self) -> Option<u32> {
        let s = &self.ctx.spec.settings;
        if !s.preview || s.passes() <= 1 {
            return None;
        }
        let Some(rate) = self.preview_rate else { return Some(8) };
        let budget = rate * self.config.target_frame_time.as_secs_f64();
        let pixels = s.width as f64 * s.height as f64;
        Some((pixels / budget.max(1.0)).sqrt().ceil().clamp(1.0, crate::render::TILE as f64) as u32)
    }

    pub fn run(mut self) {
        loop {
            if !self.shared.paused.load(Ordering::Acquire) {
                self.dispatch();
            }
            self.publish_stats(false);
            select! {
                recv(self.commands) -> m => match m {
                    Ok(m) => if !self.apply(m) { break },
                    Err(_) => break,
                },
                recv(self.events) -> e => if let Ok(e) = e { self.on_event(e) },
                default(Duration::from_millis(20)) => {},
            }
            while let Ok(e) = self.events.try_recv() {
                self.on_event(e);
            }
            self.check_deadlines();
        }
        let bye = Arc::new(ToWorker::Bye.encode());
        for s in &mut self.slots {
            if let Kind::Remote(link) = &mut s.kind {
                link.close(Some(bye.clone()), Duration::from_millis(500));
            }
        }
        self.publish_stats(true);
    }

    /// Applies a command and any queued behind it (only the newest state counts); false on
    /// stop.
    fn apply(&mut self, first: Msg) -> bool {
        let mut spec = self.ctx.spec;
        let (mut scene, mut trace) = (self.ctx.scene.clone(), self.ctx.trace.clone());
        let mut new_scene = false;
        let mut msg = Some(first);
        while let Some(m) = msg {
            spec.generation = m.generation;
            match m.command {
                Command::Stop => return false,
                Command::Camera(c) => spec.camera = c,
                Command::Settings(s) => spec.settings = s,
                Command::Scene(s, t) => {
                    (scene, trace) = (s, t);
                    new_scene = true;
                }
                Command::Shading(sh) => {
                    scene = Arc::new(Scene {
                        geometry: scene.geometry.clone(),
                        shading: (*sh).clone(),
                        camera: scene.camera,
                    });
                    new_scene = true;
                }
            }
            msg = self.commands.try_recv().ok();
        }
        let same_geometry = Arc::ptr_eq(&trace, &self.ctx.trace);
        self.ctx = Arc::new(GenContext::new(spec, trace, scene));
        let scene_msg = if new_scene { self.encode_scene(same_geometry) } else { None };
        self.frame_msg = frame_message(self.scene_hash, spec);
        for s in &mut self.slots {
            let Kind::Remote(link) = &s.kind else { continue };
            if s.state == State::Dead || !s.hello_done {
                continue; // a worker still starting gets the newest scene and frame after its hello
            }
            if new_scene {
                if let Some(f) = &scene_msg {
                    link.send(f.clone());
                }
                s.scene_ready = None;
                s.state = State::Starting;
                s.waiting_since = Instant::now();
            }
            link.send(self.frame_msg.clone());
        }
        self.acc = Accumulator::new(spec.settings, spec.generation);
        self.acc.begin(&self.shared.film);
        self.queue = Queue { retry: VecDeque::new(), generation: spec.generation, preview: None, phase: 0, tile: 0 };
        self.queue.preview = self.preview_stride();
        self.gen_start = Instant::now();
        self.gen_samples = 0;
        self.preview_samples = 0;
        self.preview_seconds = None;
        self.tiles_done = 0;
        self.converge_seconds = None;
        true
    }

    fn dispatch(&mut self) {
        let settings = self.ctx.spec.settings;
        loop {
            let mut sent = false;
            for id in 0..self.slots.len() {
                let s = &self.slots[id];
                let ready = s.state == State::Ready && s.in_flight.len() < s.stats.capacity;
                if !ready {
                    continue;
                }
                let Some(job) = self.queue.next(&settings) else { return };
                let s = &mut self.slots[id];
                let now = Instant::now();
                s.in_flight.insert(job, now);
                s.busy_since.get_or_insert(now);
                match &s.kind {
                    Kind::Local(pool) => {
                        pool.submit(id, job, self.ctx.clone(), self.shared.generation.clone(), self.events_tx.clone())
                    }
                    Kind::Remote(link) => link.send(Arc::new(ToWorker::Tile(job).encode())),
                }
                sent = true;
            }
            if !sent {
                return;
            }
        }
    }

    fn finish_job(&mut self, id: usize, job: &Job) -> bool {
        let s = &mut self.slots[id];
        let known = s.in_flight.remove(job).is_some();
        if s.in_flight.is_empty()
            && let Some(t) = s.busy_since.take()
        {
            s.busy += t.elapsed();
        }
        known
    }

    fn on_event(&mut self, e: Event) {
        let (id, msg, bytes) = match e {
            Event::Gone { id, reason } => return self.drop_worker(id, reason),
            Event::Message { id, msg, bytes } => (id, msg, bytes),
        };
        let Some(s) = self.slots.get_mut(id) else { return };
        if s.state == State::Dead {
            return;
        }
        s.last_heard = Instant::now();
        s.stats.bytes_received += bytes;
        match msg {
            FromWorker::Hello { version, threads } => {
                if version != PROTOCOL_VERSION {
                    let r = format!(
                        "refused: it speaks worker protocol version {version}, this session speaks version {PROTOCOL_VERSION} (install the same freeform on both sides)"
                    );
                    return self.drop_worker(id, r);
                }
                s.hello_done = true;
                s.stats.threads = threads;
                s.stats.capacity = self.config.tiles_in_flight.max(2 * threads as usize);
                s.waiting_since = Instant::now();
                if let (Kind::Remote(link), Some(f)) = (&s.kind, &self.scene_frame) {
                    link.send(f.clone());
                    if let Some(shading) = &self.shading_frame {
                        link.send(shading.clone());
                    }
                    link.send(self.frame_msg.clone());
                }
            }
            FromWorker::SceneReady { hash, build_seconds } => {
                if hash == self.scene_hash {
                    s.scene_ready = Some(hash);
                    s.state = State::Ready;
                    let what = if hash == self.geometry_hash {
                        s.stats.scene_build_seconds = Some(build_seconds);
                        format!("scene built in {build_seconds:.3} s")
                    } else {
                        "new shading applied to the scene it built".into()
                    };
                    let line = format!("worker {id} `{}` ready: {what}", s.stats.label);
                    self.shared.log(line);
                }
            }
            FromWorker::Skipped(job) => {
                if self.finish_job(id, &job) && job.generation == self.queue.generation {
                    self.queue.retry.push_back(job);
                }
            }
            FromWorker::Error(e) => self.drop_worker(id, format!("it reported: {e}")),
            FromWorker::Tile(r) => {
                let job = r.job;
                if !self.finish_job(id, &job) {
                    return self.drop_worker(id, format!("malformed message: a result for tile {job:?}, never asked"));
                }
                let s = &mut self.slots[id];
                s.stats.tiles += 1;
                s.stats.samples += r.samples;
                if job.generation != self.ctx.spec.generation {
                    self.stale_tiles += 1;
                    return;
                }
                let rect = self.ctx.spec.settings.rect(job.kind, job.tile);
                let (want, aux_ok, split) = match job.kind {
                    JobKind::Preview { stride } => {
                        let (xs, ys) = crate::render::preview_points(rect, stride);
                        let n = xs.len() * ys.len();
                        (n, r.aux.len() == n, n)
                    }
                    // Interleaved passes carry the light and texture sums the filter needs.
                    JobKind::Pass { .. } => {
                        let split = if self.ctx.spec.settings.interleave > 1 { rect.pixels() } else { 0 };
                        (rect.pixels(), r.aux.is_empty() || r.aux.len() == rect.pixels(), split)
                    }
                };
                let split_ok = r.light.len() == split && r.albedo.len() == split && r.cover.len() == split;
                if r.values.len() != want || !aux_ok || !split_ok {
                    return self.drop_worker(
                        id,
                        format!("malformed message: tile {} has {} values", job.tile, r.values.len()),
                    );
                }
                self.gen_samples += r.samples;
                self.tiles_done += 1;
                let preview = matches!(job.kind, JobKind::Preview { .. });
                if preview {
                    self.preview_samples += r.samples;
                }
                self.acc.add(r, &self.shared.film);
                if preview && self.preview_seconds.is_none() && self.acc.preview_done() {
                    let secs = self.gen_start.elapsed().as_secs_f64().max(1e-6);
                    self.preview_seconds = Some(secs);
                    let rate = self.preview_samples as f64 / secs;
                    self.preview_rate = Some(self.preview_rate.map_or(rate, |r| 0.5 * (r + rate)));
                    self.publish_stats(true);
                }
                if self.acc.converged() && self.converge_seconds.is_none() {
                    self.converge_seconds = Some(self.gen_start.elapsed().as_secs_f64());
                    self.publish_stats(true);
                }
            }
        }
    }
}
