//! The worker side of the protocol: `freeform worker` reads requests from its input, traces
//! tiles on its own rayon pool and writes results to its output.
//!
//! Tile requests of a superseded generation are answered "skipped" without tracing, so a
//! camera move costs a worker at most the tiles it is already tracing. For tests, [`Faults`]
//! makes a worker die, babble or stall after some tiles.

use std::io::{BufWriter, Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use crossbeam::channel::{Receiver, unbounded};

use crate::codec::{decode_scene, decode_shading};
use crate::material::btf::Btf;
use crate::scene::Scene;
use crate::trace_scene::TraceScene;

use super::job::GenContext;
use super::protocol::{
    FromWorker, MAX_FRAME, PROTOCOL_VERSION, ProtocolError, ToWorker, read_frame, shading_hash, write_frame,
};
use super::wire::content_hash;

/// Test-only fault injection: what goes wrong after this many tile results.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Faults {
    /// Exit (status 3) after sending this many tile results.
    pub die_after_tiles: Option<u64>,
    /// Send a malformed frame in place of result number N + 1.
    pub garbage_after_tiles: Option<u64>,
    /// Stop answering (but stay alive) after this many tile results.
    pub stall_after_tiles: Option<u64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ServeOptions {
    pub threads: usize,
    /// The version this worker announces (other than [`PROTOCOL_VERSION`] only in tests).
    pub protocol_version: u32,
    pub faults: Faults,
}

impl Default for ServeOptions {
    fn default() -> Self {
        Self { threads: rayon::current_num_threads(), protocol_version: PROTOCOL_VERSION, faults: Faults::default() }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error("{0}")]
    Protocol(#[from] ProtocolError),
    #[error("the session speaks worker protocol version {theirs}, this worker speaks version {ours}")]
    Version { ours: u32, theirs: u32 },
    #[error("the input ended before the session's hello")]
    NoHello,
    #[error("expected the session's hello, got another message")]
    NotHello,
    #[error("cannot build the thread pool: {0}")]
    Pool(String),
}

fn writer(out: impl Write, frames: Receiver<Vec<u8>>, faults: Faults) {
    let mut w = BufWriter::with_capacity(1 << 16, out);
    let mut tiles = 0u64;
    while let Ok(f) = frames.recv() {
        let mut batch = vec![f];
        batch.extend(frames.try_iter());
        for f in batch {
            let is_tile = f.first() == Some(&2);
            if is_tile && faults.stall_after_tiles.is_some_and(|n| tiles >= n) {
                let _ = w.flush();
                loop {
                    std::thread::park();
                }
            }
            if is_tile && faults.garbage_after_tiles.is_some_and(|n| tiles >= n) {
                let _ = w.write_all(b"\x10\x00\x00\x00\xeethis is garbage");
                let _ = w.flush();
                continue;
            }
            if write_frame(&mut w, &f).is_err() {
                return;
            }
            if is_tile {
                tiles += 1;
                if faults.die_after_tiles.is_some_and(|n| tiles >= n) {
                    let _ = w.flush();
                    std::process::exit(3);
                }
            }
        }
        if w.flush().is_err() {
            return;
        }
    }
    let _ = w.flush();
}

/// Serves one session until its `Bye` or the end of the input.
/// What a worker has: the scene (named by `hash`), the hash of the last whole scene sent (its
/// geometry, what shading messages apply to), the build and that scene's BTFs (what a shading
/// message may keep).
struct Built {
    hash: u64,
    geometry: u64,
    scene: Arc<Scene>,
    trace: Arc<TraceScene>,
    btfs: Vec<Arc<Btf>>,
}

pub fn serve(mut input: impl Read, output: impl Write + Send + 'static, opts: &ServeOptions) -> Result<(), ServeError> {
    let first = read_frame(&mut input, MAX_FRAME)?.ok_or(ServeError::NoHello)?;
    let ToWorker::Hello { version } = ToWorker::decode(&first)? else {
        return Err(ServeError::NotHello);
    };
    let (tx, rx) = unbounded::<Vec<u8>>();
    let faults = opts.faults;
    let out = std::thread::spawn(move || writer(output, rx, faults));
    let threads = opts.threads.max(1);
    let _ = tx.send(FromWorker::Hello { version: opts.protocol_version, threads: threads as u32 }.encode());
    if version != opts.protocol_version {
        drop(tx);
        let _ = out.join();
        return Err(ServeError::Version { ours: opts.protocol_version, theirs: version });
    }
    let pool =
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| ServeError::Pool(e.to_string()))?;
    let current = Arc::new(AtomicU64::new(0));
    let mut scene: Option<Built> = None;
    let mut ctx: Option<Arc<GenContext>> = None;
    let error = |e: String| FromWorker::Error(e).encode();
    while let Some(frame) = read_frame(&mut input, MAX_FRAME)? {
        match ToWorker::decode(&frame)? {
            ToWorker::Hello { .. } => return Err(ServeError::NotHello),
            ToWorker::Bye => break,
            ToWorker::Scene { hash, geometry, bytes } => {
                if content_hash(&bytes) != hash {
                    let _ = tx.send(error(format!("the scene's bytes do not match its hash {hash:016x}")));
                    continue;
                }
                let s = match decode_scene(&bytes) {
                    Ok(s) => s,
                    Err(e) => {
                        let _ = tx.send(error(format!("the scene does not decode: {e}")));
                        continue;
                    }
                };
                if let Err(e) = s.validate() {
                    let _ = tx.send(error(format!("the scene is invalid: {e}")));
                    continue;
                }
                let t0 = Instant::now();
                let ts = match pool.install(|| TraceScene::try_build(&s, &geometry)) {
                    Ok(ts) => ts,
                    Err(e) => {
                        let _ = tx.send(error(format!("the scene does not fit: {e}")));
                        continue;
                    }
                };
                let build_seconds = t0.elapsed().as_secs_f64();
                let btfs = s.shading.btfs.clone();
                scene = Some(Built { hash, geometry: hash, scene: Arc::new(s), trace: Arc::new(ts), btfs });
                ctx = None;
                let _ = tx.send(FromWorker::SceneReady { hash, build_seconds }.encode());
            }
            ToWorker::Shading { hash, geometry, keep_btfs, bytes } => {
                let Some(Built { hash: h, scene: s, btfs, .. }) = scene.as_mut().filter(|c| c.geometry == geometry)
                else {
                    let _ = tx.send(error(format!("shading for geometry {geometry:016x}, which was never sent")));
                    continue;
                };
                if shading_hash(geometry, keep_btfs, &bytes) != hash {
                    let _ = tx.send(error(format!("the shading's bytes do not match its hash {hash:016x}")));
                    continue;
                }
                // In place (the tiles in flight keep the old scene), the built geometry kept.
                ctx = None;
                let shaded = Arc::make_mut(s);
                let applied = decode_shading(&bytes).map_err(|e| e.to_string()).and_then(|mut shading| {
                    if keep_btfs {
                        shading.btfs = btfs.clone();
                    }
                    let before = std::mem::replace(&mut shaded.shading, shading);
                    shaded.validate().map_err(|e| {
                        shaded.shading = before;
                        e.to_string()
                    })
                });
                if let Err(e) = applied {
                    let _ = tx.send(error(format!("the shading does not apply: {e}")));
                    continue;
                }
                *h = hash;
                let _ = tx.send(FromWorker::SceneReady { hash, build_seconds: 0.0 }.encode());
            }
            ToWorker::Frame { scene_hash, spec } => match &scene {
                Some(Built { hash: h, scene: s, trace: ts, .. }) if *h == scene_hash => {
                    ctx = Some(Arc::new(GenContext::new(spec, ts.clone(), s.clone())));
                    current.store(spec.generation, Ordering::Release);
                }
                _ => {
                    let _ = tx.send(error(format!("a frame for scene {scene_hash:016x}, which was never sent")));
                }
            },
            ToWorker::Tile(job) => {
                let Some(c) = ctx.clone().filter(|c| c.accepts(&job)) else {
                    let _ = tx.send(FromWorker::Skipped(job).encode());
                    continue;
                };
                let (tx, current) = (tx.clone(), current.clone());
                pool.spawn_fifo(move || {
                    let msg = if current.load(Ordering::Acquire) != job.generation {
                        FromWorker::Skipped(job)
                    } else {
                        FromWorker::Tile(c.run(job))
                    };
                    let _ = tx.send(msg.encode());
                });
            }
        }
    }
    drop(pool);
    drop(tx);
    let _ = out.join();
    Ok(())
}
