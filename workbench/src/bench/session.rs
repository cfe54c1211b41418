//! The `session` group: the render session's throughput in-process against 1 and 2 worker
//! processes on this machine (scaling efficiency, and the image's difference, which must be
//! zero), bytes per frame over the pipes, scene upload time for the large scene, and time
//! from camera stop to a converged image (RMSE against a long reference).

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use glam::Vec3;
use renderer::camera::Camera;
use renderer::codec::encode_scene;
use renderer::glam::DVec3;
use renderer::render::{RenderSettings, render, scene_camera};
use renderer::scene::Scene;
use renderer::session::{FilmView, RenderSession, SessionConfig, SessionSettings, WorkerCommand};
use renderer::trace_scene::{GeometrySettings, TraceScene};

use super::report::{Report, Row};
use super::scenes;

const TIMEOUT: Duration = Duration::from_secs(600);

fn worker(threads: usize) -> anyhow::Result<WorkerCommand> {
    let exe = std::env::current_exe().context("cannot find the freeform binary")?;
    let args = vec!["worker".into(), "--threads".into(), threads.to_string()];
    Ok(WorkerCommand { program: exe.to_string_lossy().into_owned(), args })
}

/// Root mean square and largest difference of linear RGB (clamped to [0, 1]).
pub(crate) fn rmse(a: &[Vec3], b: &[Vec3]) -> (f64, f64) {
    let (mut s, mut m) = (0.0, 0.0f64);
    for (p, q) in a.iter().zip(b) {
        let d = (p.clamp(Vec3::ZERO, Vec3::ONE) - q.clamp(Vec3::ZERO, Vec3::ONE)).as_dvec3();
        s += d.length_squared() / 3.0;
        m = m.max(d.abs().max_element());
    }
    ((s / a.len().max(1) as f64).sqrt(), m)
}

fn start(
    scene: &Arc<Scene>,
    ts: &Arc<TraceScene>,
    cam: Camera,
    config: SessionConfig,
) -> anyhow::Result<RenderSession> {
    // Warm up (workers started, scene built) on a one-tile image before measuring.
    let warm = SessionSettings { preview: false, ..SessionSettings::new(16, 16, 1) };
    let s = RenderSession::start(scene.clone(), ts.clone(), cam, warm, config)?;
    if s.wait_converged(TIMEOUT).is_none() {
        bail!("the session did not start: {:?}", s.log());
    }
    Ok(s)
}

struct Throughput {
    label: &'static str,
    local: usize,
    workers: Vec<(usize, usize)>, // (processes, threads each)
}

pub fn run(rep: &mut Report, _out: &Path, quick: bool) -> anyhow::Result<()> {
    let scene = Arc::new(import::default_scene());
    let ts = Arc::new(TraceScene::build(&scene, &GeometrySettings::default()));
    let cam = scene_camera(&scene);
    let cores = rayon::current_num_threads();
    let (w, h, spp) = if quick { (160, 120, 2) } else { (640, 480, 8) };
    let settings = SessionSettings { samples_per_pass: 1, preview: false, ..SessionSettings::new(w, h, spp) };
    let cases = [
        Throughput { label: "in-process", local: cores, workers: vec![] },
        Throughput { label: "1 worker process", local: 0, workers: vec![(1, cores)] },
        Throughput { label: "2 worker processes", local: 0, workers: vec![(2, (cores / 2).max(1))] },
        Throughput {
            label: "in-process + 1 worker",
            local: (cores / 2).max(1),
            workers: vec![(1, (cores / 2).max(1))],
        },
    ];
    // Rounds over all cases, keeping each case's best: the machine's cores are shared with
    // other work, and interleaving spreads its load over the cases evenly.
    type Run = (f64, FilmView, u64, renderer::session::SessionStats);
    let mut best: Vec<Option<Run>> = vec![None; cases.len()];
    for _ in 0..if quick { 1 } else { 3 } {
        for (k, c) in cases.iter().enumerate() {
            let mut cmds = Vec::new();
            for &(n, t) in &c.workers {
                cmds.extend(std::iter::repeat_n(worker(t)?, n));
            }
            let config = SessionConfig { local_threads: c.local, workers: cmds, ..SessionConfig::default() };
            let session = start(&scene, &ts, cam, config)?;
            let before = session.stats();
            let t0 = Instant::now();
            session.set_settings(settings)?;
            let view = session.wait_converged(TIMEOUT).context("the frame did not converge")?;
            let secs = t0.elapsed().as_secs_f64();
            let st = session.stop();
            let total = |s: &renderer::session::SessionStats| -> u64 {
                s.workers.iter().map(|w| w.bytes_sent + w.bytes_received).sum()
            };
            let bytes = total(&st) - total(&before);
            if best[k].as_ref().is_none_or(|b| secs < b.0) {
                best[k] = Some((secs, view, bytes, st));
            }
        }
    }
    let mut base: Option<(f64, Vec<Vec3>)> = None;
    for (c, b) in cases.iter().zip(best) {
        let Some((secs, view, bytes, st)) = b else { bail!("no run") };
        let rate = (w * h * spp) as f64 / secs / 1e6;
        let (base_rate, base_px) = base.get_or_insert_with(|| (rate, view.pixels.clone()));
        let (e, m) = rmse(&view.pixels, base_px);
        let per_worker = st
            .workers
            .iter()
            .map(|x| format!("{} {:.3}", x.label.rsplit('/').next().unwrap_or_default(), x.samples_per_second / 1e6))
            .collect::<Vec<_>>()
            .join("; ");
        rep.rows.push(Row {
            group: "session".into(),
            scene: "default".into(),
            method: c.label.into(),
            setting: format!(
                "{w}x{h} {spp} spp 1 per pass; efficiency {:.1}%; {:.2} MB/frame; per worker Msamples/s: {per_worker}",
                100.0 * rate / *base_rate,
                bytes as f64 / spp as f64 / 1e6
            ),
            threads: Some(cores),
            mrays_per_s: Some(rate),
            build_s: Some(secs),
            memory_bytes: Some((bytes / spp as u64) as usize),
            max_error: Some(m),
            rms_error: Some(e),
            rays: Some((w * h * spp) as usize),
            ..Default::default()
        });
    }
    let (codec, frame_bytes) = codec_seconds(w, h);
    let frame_secs = base.as_ref().map(|b| (w * h) as f64 / (b.0 * 1e6)).unwrap_or(f64::NAN);
    rep.rows.push(Row {
        group: "session".into(),
        scene: "default".into(),
        method: "protocol codec".into(),
        setting: format!(
            "encode + frame + decode one pass of {w}x{h} tile results: {:.1}% of an in-process pass ({:.3} s)",
            100.0 * codec / frame_secs,
            frame_secs
        ),
        build_s: Some(codec),
        memory_bytes: Some(frame_bytes),
        ..Default::default()
    });
    rep.section(
        "Session: throughput and scaling",
        &format!(
            "The default scene at {w}x{h}, {spp} passes of 1 sample, after warm-up (workers started, scene built). \
             `mrays_per_s` is millions of primary samples per second (each also traces up to two shadow rays); \
             `build_s` is the frame's seconds; `memory_bytes` is the bytes per frame (one pass) over the pipes, both \
             ways; errors are against the in-process image (bit-identical: 0). Efficiency is throughput against \
             in-process on the same {cores} cores, which are shared with the worker processes' pipe traffic."
        ),
    );
    rep.table(|r| r.group == "session" && r.scene == "default");

    // Scene upload: encode, pipe and build the large scene in a worker.
    let large_n = if quick { 2_000 } else { 100_000 };
    let large = Arc::new(scenes::large(large_n)?);
    let t0 = Instant::now();
    let bytes = encode_scene(&large).len();
    let encode = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let lts = Arc::new(TraceScene::build(&large, &GeometrySettings::default()));
    let build = t0.elapsed().as_secs_f64();
    let lcam = scenes::large_camera(&large);
    let t0 = Instant::now();
    let config = SessionConfig { local_threads: 0, workers: vec![worker(cores)?], ..SessionConfig::default() };
    let session = start(&large, &lts, lcam, config)?;
    let ready = t0.elapsed().as_secs_f64();
    let st = session.stop();
    let worker_build = st.workers.first().and_then(|w| w.scene_build_seconds).unwrap_or(f64::NAN);
    for (method, secs, setting) in [
        (
            "scene upload",
            ready,
            format!("start, hello, send {:.1} MB, decode, build, trace one tile", bytes as f64 / 1e6),
        ),
        ("  of which worker build", worker_build, "TraceScene::build in the worker".to_string()),
        ("  of which encode", encode, "encode_scene in the session".to_string()),
        ("in-process build", build, "TraceScene::build here, for comparison".to_string()),
    ] {
        rep.rows.push(Row {
            group: "session".into(),
            scene: "large".into(),
            method: method.into(),
            setting,
            build_s: Some(secs),
            memory_bytes: Some(bytes),
            primitives: Some(large.patches.len()),
            ..Default::default()
        });
    }
    edits(rep, &large, &lts, lcam, cores)?;
    rep.section(
        "Session: scene upload and shading edits",
        &format!(
            "The large scene ({} patches) sent to one worker process; `build_s` is seconds. Edits: a material's \
             colour changed on the same `TraceScene`, timed from `set_scene` to the first tile of the new image \
             (median of 5; the film 320x240 with the preview); workers receive the shading alone \
             (`memory_bytes`: bytes sent per edit) and keep what they built. The scene's copy with the edit is made \
             before the clock starts and shown as its own row.",
            large.patches.len()
        ),
    );
    rep.table(|r| r.group == "session" && r.scene == "large");

    converge(rep, &scene, &ts, cam, quick)?;
    moving(rep, quick)?;
    analysis_cost(rep, quick)?;
    Ok(())
}

/// Surface analysis against plain shading per pixel (issue 21): `scenes/exterior.toml` and the
/// bare beetle hood (default lights) rendered in-process, lit and in each analysis mode, best
/// of 3; `build_s` is seconds per frame, the setting gives the ratio to the lit frame.
fn analysis_cost(rep: &mut Report, quick: bool) -> anyhow::Result<()> {
    let (w, h, spp) = if quick { (160, 120, 1) } else { (480, 360, 4) };
    let hood = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/models/iges/beetle_front_hood.igs");
    let hood = import::load(&hood).with_context(|| format!("bench model {}", hood.display()))?.scene;
    for (name, base) in [("exterior", super::lighting::exterior()?), ("beetle hood", hood)] {
        let ts = TraceScene::build(&base, &GeometrySettings::default());
        let cam = scene_camera(&base);
        let settings = RenderSettings { width: w, height: h, samples_per_pixel: spp };
        let time = |scene: &Scene| {
            (0..3)
                .map(|_| {
                    let t0 = Instant::now();
                    std::hint::black_box(render(&ts, scene, &cam, &settings, &|_, _| {}));
                    t0.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min)
        };
        let lit = time(&base);
        let mut modes = vec![("lit".to_string(), lit)];
        for m in renderer::analysis::Analysis::NAMES {
            let mut scene = base.clone();
            let a = renderer::analysis::Analysis::named(m).context("a mode")?;
            scene.shading.analysis = Some(a.resolve(&ts, &cam, w, h));
            modes.push((m.to_string(), time(&scene)));
        }
        for (m, secs) in modes {
            rep.rows.push(Row {
                group: "session".into(),
                scene: "analysis".into(),
                method: format!("{name}: {m}"),
                setting: format!("{w}x{h} x {spp} spp in-process; {:.2}x the lit frame's time", secs / lit),
                threads: Some(rayon::current_num_threads()),
                build_s: Some(secs),
                mrays_per_s: Some((w * h * spp) as f64 / secs / 1e6),
                ..Default::default()
            });
        }
    }
    rep.section(
        "Session: surface analysis against plain shading",
        "Each analysis mode colours the camera ray's first hit from its exact derivatives, with no light or shadow rays; `build_s` is a frame's seconds (best of 3), `mrays_per_s` millions of camera samples per second, the setting the ratio to the lit frame (the issue's bound: 1.3x).",
    );
    rep.table(|r| r.group == "session" && r.scene == "analysis");
    Ok(())
}

/// The paper's figures (section 6: the exterior and interior scenes at 640x480 on a dual
/// 2.4 GHz Opteron PC).
const PAPER_EXTERIOR_FPS: f64 = 3.0;
const PAPER_INTERIOR_FPS: f64 = 0.86;

/// A design review's two states on `scenes/exterior.toml` at 640x480 on 2 threads: the camera
/// orbiting (a new camera as soon as the last frame is on show: the frames per second the
/// session sustains, each a whole filtered preview upscaled to 640x480), then at rest: seconds
/// from the stop to an RMSE under 0.01 against a 256-spp reference and to 64 spp.
fn moving(rep: &mut Report, quick: bool) -> anyhow::Result<()> {
    const THRESHOLD: f64 = 0.01;
    let (w, h, spp, ref_spp, frames) = if quick { (160, 120, 16, 64, 20) } else { (640, 480, 64, 256, 90) };
    let threads = 2;
    let config = SessionConfig { local_threads: threads, ..SessionConfig::default() };
    let target = config.target_frame_time.as_secs_f64();
    // The interior first: its orbit alone (its still is not a Done-when figure).
    {
        let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/interior.toml");
        let scene = Arc::new(import::load(&p).with_context(|| format!("bench scene {}", p.display()))?.scene);
        let ts = Arc::new(TraceScene::build(&scene, &GeometrySettings::default()));
        let cam = scene_camera(&scene);
        let session = start(&scene, &ts, cam, config.clone())?;
        session.set_settings(SessionSettings { interleave: 3, ..SessionSettings::new(w, h, spp) })?;
        let o = orbit_frames(&session, cam, frames, w, h)?;
        session.stop();
        rep.rows.push(o.row("interior", w, h, frames, threads, target, "2 point lights with shadows, 3 surfaces deep"));
    }
    let scene = Arc::new(super::lighting::exterior()?);
    let ts = Arc::new(TraceScene::build(&scene, &GeometrySettings::default()));
    let cam = scene_camera(&scene);
    let session = start(&scene, &ts, cam, config)?;
    let settings = SessionSettings { interleave: 3, ..SessionSettings::new(w, h, spp) };
    session.set_settings(settings)?;
    let o = orbit_frames(&session, cam, frames, w, h)?;
    let fps = o.fps();
    let (lo, hi, mid) = o.strides();
    rep.rows.push(o.row(
        "exterior",
        w,
        h,
        frames,
        threads,
        target,
        "1 light sample per point interleaved 3x3 and filtered, 3 surfaces deep",
    ));
    upload_rows(rep, &session, &o.last, mid, quick)?;
    let orbit = |k: usize| orbit_camera(cam, k);
    // The camera stops.
    let stop = orbit(10 + frames);
    let reference =
        render(&ts, &scene, &stop, &RenderSettings { width: w, height: h, samples_per_pixel: ref_spp }, &|_, _| {});
    let t0 = Instant::now();
    let g = session.set_camera(stop)?;
    let mut under: Option<(f64, f64, u32)> = None;
    let last = loop {
        let v = session.wait_for(Duration::from_millis(20), |v| v.generation == g && v.converged);
        let done = v.is_some();
        let v = v.unwrap_or_else(|| session.film());
        let t = t0.elapsed().as_secs_f64();
        if under.is_none() && v.generation == g && v.samples_per_pixel >= 1 {
            let (e, _) = rmse(&v.pixels, &reference.pixels);
            if e < THRESHOLD {
                under = Some((t, e, v.samples_per_pixel));
            }
        }
        if done {
            break (t, v);
        }
        if t > TIMEOUT.as_secs_f64() {
            bail!("the still did not converge");
        }
    };
    session.stop();
    let (e_last, m_last) = rmse(&last.1.pixels, &reference.pixels);
    let mut marks = vec![(format!("stop to {spp} spp"), last.0, e_last, spp)];
    match under {
        Some((t, e, s)) => marks.insert(0, (format!("stop to RMSE < {THRESHOLD}"), t, e, s)),
        None => {
            marks.insert(0, (format!("stop to RMSE < {THRESHOLD}: not reached by {spp} spp"), f64::NAN, e_last, spp))
        }
    }
    for (what, t, e, s) in marks {
        rep.rows.push(Row {
            group: "session".into(),
            scene: "exterior".into(),
            method: what,
            setting: format!("still: {w}x{h}, at {s} spp, interleaved 3x3 + filter; against {ref_spp} spp"),
            threads: Some(threads),
            build_s: Some(t),
            rms_error: Some(e),
            max_error: (s == spp).then_some(m_last),
            ..Default::default()
        });
    }
    for (what, f) in [("exterior", PAPER_EXTERIOR_FPS), ("interior", PAPER_INTERIOR_FPS)] {
        rep.rows.push(Row {
            group: "session".into(),
            scene: "exterior".into(),
            method: format!("paper: {what}"),
            setting: format!("moving: {f} fps at 640x480 (2006, dual 2.4 GHz Opteron, 2 CPUs)"),
            threads: Some(2),
            ..Default::default()
        });
    }
    rep.section(
        "Session: a design review, moving and at rest",
        &format!(
            "`scenes/exterior.toml` (IGES hood in car paint, glass visor, ground, HDR map, 8 light samples) at {w}x{h} on {threads} threads. Moving: the camera orbits a degree per frame, the next camera sent as soon as the last frame is whole on show: **{fps:.1} fps** sustained (the paper: {PAPER_EXTERIOR_FPS} fps exterior, {PAPER_INTERIOR_FPS} fps interior, at 640x480); `scenes/interior.toml` (two point lights, a mirror bracket, the teapot) orbits the same way. The `UI:` rows are the workbench's share of a moving frame: the film copied out of the session, and its upload (tone map, egui's texture delta) whole or at the preview's resolution, upscaled by the texture's filtering (`memory_bytes`: bytes uploaded). Each frame is a preview sized to the {:.0} fps target at 1/{mid} of the resolution per side (1/{lo} to 1/{hi}), upscaled to {w}x{h}; `build_s` is seconds per frame, `mrays_per_s` millions of preview points per second. At rest: `build_s` is seconds from the stop; errors are RMSE and largest difference (linear RGB clamped to [0, 1]) against an in-process {ref_spp}-spp render without interleaving.",
            1.0 / target
        ),
    );
    rep.table(|r| r.group == "session" && (r.scene == "exterior" || r.scene == "interior"));
    Ok(())
}

/// The camera orbited `k` degrees about its target.
fn orbit_camera(cam: Camera, k: usize) -> Camera {
    let a = (k as f64).to_radians();
    let d = cam.eye - cam.target;
    let (s, c) = a.sin_cos();
    Camera { eye: cam.target + DVec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z), ..cam }
}

/// An orbit's frames: each a new camera sent as soon as the last frame's preview is whole
/// on show.
struct Orbit {
    secs: f64,
    frames: usize,
    strides: Vec<u32>,
    points: f64,
    /// The last frame as shown (a whole preview, no pass yet).
    last: FilmView,
}

impl Orbit {
    fn fps(&self) -> f64 {
        self.frames as f64 / self.secs
    }

    /// Lowest, highest and median preview stride.
    fn strides(&self) -> (u32, u32, u32) {
        let mut s = self.strides.clone();
        s.sort_unstable();
        (s[0], s[s.len() - 1], s[s.len() / 2])
    }

    #[allow(clippy::too_many_arguments)]
    fn row(&self, scene: &str, w: u32, h: u32, frames: usize, threads: usize, target: f64, what: &str) -> Row {
        let (lo, hi, mid) = self.strides();
        Row {
            group: "session".into(),
            scene: scene.into(),
            method: "camera orbiting".into(),
            setting: format!(
                "moving: {:.1} fps at {w}x{h} shown, {frames} frames; preview 1/{mid} of the resolution per side (1/{lo} to 1/{hi}), {what}; target {:.0} fps",
                self.fps(),
                1.0 / target
            ),
            threads: Some(threads),
            mrays_per_s: Some(self.points / self.secs / 1e6),
            build_s: Some(self.secs / frames as f64),
            rays: Some(self.points as usize),
            ..Default::default()
        }
    }
}

/// Orbits `cam` a degree per frame: 10 frames to find the rate that sizes the preview, then
/// `frames` timed.
fn orbit_frames(session: &RenderSession, cam: Camera, frames: usize, w: u32, h: u32) -> anyhow::Result<Orbit> {
    let frame = |k: usize| -> anyhow::Result<(Option<u32>, FilmView)> {
        let g = session.set_camera(orbit_camera(cam, k))?;
        let Some(v) = session.wait_for(TIMEOUT, |v| v.generation == g && v.preview_done) else {
            bail!("frame {k}: the preview did not land");
        };
        Ok((session.stats().preview_stride, v))
    };
    let mut last = None;
    for k in 0..10 {
        last = Some(frame(k)?.1);
    }
    let t0 = Instant::now();
    let mut strides = Vec::new();
    for k in 10..10 + frames {
        let (s, v) = frame(k)?;
        strides.push(s.unwrap_or(1));
        last = Some(v);
    }
    let secs = t0.elapsed().as_secs_f64();
    let points =
        strides.iter().map(|&s| renderer::render::preview_grid(w, h, s)).map(|(a, b)| (a * b) as f64).sum::<f64>();
    Ok(Orbit { secs, frames, strides, points, last: last.context("no frame")? })
}

/// The workbench's upload of a moving frame (`gui::viewport::FilmTexture::upload` on a
/// headless egui context, each upload followed by an empty egui frame that takes the texture
/// delta): the session's film copied out, then tone mapped and handed to egui whole, or at
/// the preview's own resolution for the texture's filtering to upscale. The GPU's copy of
/// the texture is not in these figures (it scales with the pixels uploaded).
fn upload_rows(
    rep: &mut Report,
    session: &RenderSession,
    view: &FilmView,
    stride: u32,
    quick: bool,
) -> anyhow::Result<()> {
    use crate::gui::viewport::FilmTexture;
    let n = if quick { 5 } else { 40 };
    let t0 = Instant::now();
    for _ in 0..n {
        std::hint::black_box(session.film());
    }
    let snapshot = t0.elapsed().as_secs_f64() / n as f64;
    let ctx = egui::Context::default();
    let tone = renderer::tonemap::ToneMap {
        operator: renderer::tonemap::Operator::Filmic,
        exposure_ev: 0.0,
        auto_exposure: true,
    };
    let cam = Camera::look_at(DVec3::Z, DVec3::ZERO, DVec3::Y, 40.0);
    let secs = |stride: Option<u32>| {
        let mut f = FilmTexture::default();
        let mut best = f64::INFINITY;
        for k in 0..n {
            let t0 = Instant::now();
            f.upload(&ctx, view, &tone, (k as u64, 0, 0), &[], &cam, &[], stride);
            let _ = ctx.run_ui(egui::RawInput::default(), |_| {});
            best = best.min(t0.elapsed().as_secs_f64());
        }
        (best, f.uploaded_pixels)
    };
    let (full, full_px) = secs(None);
    let (small, small_px) = secs(Some(stride));
    for (method, s, px) in [
        ("UI: film copied out of the session".to_string(), snapshot, view.pixels.len()),
        ("UI: upload, the whole film".to_string(), full, full_px),
        (format!("UI: upload, preview-sized (1/{stride} per side)"), small, small_px),
    ] {
        rep.rows.push(Row {
            group: "session".into(),
            scene: "exterior".into(),
            method,
            setting: format!("a moving frame of {}x{}: {px} pixels uploaded", view.width, view.height),
            build_s: Some(s),
            memory_bytes: Some(px * 4),
            ..Default::default()
        });
    }
    Ok(())
}

/// Edit-to-first-pixel: a material edit on `scene` (same geometry) until the first tile of the
/// new image, in-process and with two worker processes.
fn edits(rep: &mut Report, scene: &Arc<Scene>, ts: &Arc<TraceScene>, cam: Camera, cores: usize) -> anyhow::Result<()> {
    let film = SessionSettings { samples_per_pass: 1, preview: true, ..SessionSettings::new(320, 240, 16) };
    let per_worker = (cores / 2).max(1);
    let cases = [
        ("edit, in-process", SessionConfig { local_threads: cores, ..SessionConfig::default() }),
        (
            "edit, 2 worker processes",
            SessionConfig {
                local_threads: 0,
                workers: vec![worker(per_worker)?, worker(per_worker)?],
                ..SessionConfig::default()
            },
        ),
    ];
    let mut copies = Vec::new();
    for (label, config) in cases {
        let session = start(scene, ts, cam, config)?;
        session.set_settings(film)?;
        if session.wait_converged(TIMEOUT).is_none() {
            bail!("{label}: the first image did not converge");
        }
        let sent = |s: &RenderSession| s.stats().workers.iter().map(|w| w.bytes_sent).sum::<u64>();
        let (mut secs, mut bytes) = (Vec::new(), 0u64);
        for k in 0..5 {
            let t0 = Instant::now();
            let mut edited = (**scene).clone();
            edited.shading.materials[0].bsdf =
                edited.shading.materials[0].bsdf.map_diffuse(|_| DVec3::new(0.2 * k as f64, 0.5, 0.8));
            copies.push(t0.elapsed().as_secs_f64());
            let before = sent(&session);
            let t0 = Instant::now();
            let g = session.set_scene(Arc::new(edited), ts.clone())?;
            if session.wait_for(TIMEOUT, |f| f.generation == g && f.shown).is_none() {
                bail!("{label}: no tile of the edited image");
            }
            secs.push(t0.elapsed().as_secs_f64());
            session.wait_converged(TIMEOUT);
            bytes = bytes.max(sent(&session) - before);
        }
        session.stop();
        secs.sort_by(f64::total_cmp);
        rep.rows.push(Row {
            group: "session".into(),
            scene: "large".into(),
            method: label.into(),
            setting: "material colour changed; seconds to the first tile of the new image".into(),
            build_s: Some(secs[secs.len() / 2]),
            memory_bytes: Some(bytes as usize),
            primitives: Some(scene.patches.len()),
            ..Default::default()
        });
    }
    copies.sort_by(f64::total_cmp);
    rep.rows.push(Row {
        group: "session".into(),
        scene: "large".into(),
        method: "edit: the scene's copy".into(),
        setting: "Scene::clone with the edit, on the caller's thread (the workbench's UI thread)".into(),
        build_s: Some(copies[copies.len() / 2]),
        primitives: Some(scene.patches.len()),
        ..Default::default()
    });
    Ok(())
}

/// Seconds to encode, frame, read and decode one pass of tile results for a `w x h` image
/// (with the pass-0 auxiliary data), and the bytes.
fn codec_seconds(w: u32, h: u32) -> (f64, usize) {
    use renderer::pixel_aux::PixelAux;
    use renderer::render::{tile_count, tile_rect};
    use renderer::session::job::{Job, JobKind, TileResult};
    use renderer::session::protocol::{FromWorker, MAX_FROM_WORKER, read_frame, write_frame};
    let msgs: Vec<FromWorker> = (0..tile_count(w, h))
        .map(|t| {
            let n = tile_rect(t, w, h).pixels();
            let job = Job { generation: 1, tile: t, kind: JobKind::Pass { pass: 0 } };
            let values = (0..n).map(|k| Vec3::splat(k as f32 * 0.01)).collect();
            FromWorker::Tile(TileResult {
                job,
                values,
                aux: vec![PixelAux::BACKGROUND; n],
                light: Vec::new(),
                albedo: Vec::new(),
                cover: Vec::new(),
                samples: n as u64,
            })
        })
        .collect();
    let t0 = Instant::now();
    let mut pipe = Vec::new();
    for m in &msgs {
        let _ = write_frame(&mut pipe, &m.encode());
    }
    let mut r = &pipe[..];
    let mut n = 0;
    while let Ok(Some(f)) = read_frame(&mut r, MAX_FROM_WORKER) {
        n += FromWorker::decode(&f).is_ok() as usize;
    }
    std::hint::black_box(n);
    (t0.elapsed().as_secs_f64(), pipe.len())
}

/// Camera moves, then stops: time to the first full pass, to an RMSE under the threshold,
/// and to convergence, against a long in-process reference.
fn converge(
    rep: &mut Report,
    scene: &Arc<Scene>,
    ts: &Arc<TraceScene>,
    cam: Camera,
    quick: bool,
) -> anyhow::Result<()> {
    let (w, h, spp, ref_spp) = if quick { (160, 120, 4, 32) } else { (320, 240, 16, 128) };
    const THRESHOLD: f64 = 0.01;
    let reference =
        render(ts, scene, &cam, &RenderSettings { width: w, height: h, samples_per_pixel: ref_spp }, &|_, _| {});
    let settings = SessionSettings { samples_per_pass: 1, preview: true, ..SessionSettings::new(w, h, spp) };
    let session = start(scene, ts, cam, SessionConfig::default())?;
    session.set_settings(settings)?;
    for k in 0..5 {
        let c = Camera { eye: cam.eye + DVec3::new(0.1 * (5 - k) as f64, 0.0, 0.0), ..cam };
        session.set_camera(c)?;
        std::thread::sleep(Duration::from_millis(30));
    }
    session.set_camera(cam)?;
    let t0 = Instant::now();
    let g = session.generation();
    let mut marks: Vec<(String, f64, f64, f64, u32)> = Vec::new();
    let (mut first_pass, mut under) = (false, false);
    let last: FilmView = loop {
        let v = session.wait_for(Duration::from_millis(5), |v| v.generation == g && v.converged);
        let done = v.is_some();
        let v = v.unwrap_or_else(|| session.film());
        let t = t0.elapsed().as_secs_f64();
        if v.generation == g {
            let (e, m) = rmse(&v.pixels, &reference.pixels);
            if !first_pass && v.samples_per_pixel >= 1 {
                first_pass = true;
                marks.push(("first full pass".into(), t, e, m, v.samples_per_pixel));
            }
            if !under && v.samples_per_pixel >= 1 && e < THRESHOLD {
                under = true;
                marks.push((format!("RMSE under {THRESHOLD}"), t, e, m, v.samples_per_pixel));
            }
        }
        if done {
            break v;
        }
        if t > TIMEOUT.as_secs_f64() {
            bail!("no convergence");
        }
    };
    let t = t0.elapsed().as_secs_f64();
    let (e, m) = rmse(&last.pixels, &reference.pixels);
    marks.push((format!("converged ({spp} spp)"), t, e, m, last.samples_per_pixel));
    let st = session.stop();
    for (what, secs, e, m, s) in marks {
        rep.rows.push(Row {
            group: "session".into(),
            scene: "converge".into(),
            method: what,
            setting: format!("{w}x{h}, at {s} spp; {:.1} fps", st.frames_per_second),
            threads: Some(rayon::current_num_threads()),
            build_s: Some(secs),
            rms_error: Some(e),
            max_error: Some(m),
            ..Default::default()
        });
    }
    rep.section(
        "Session: camera stop to converged image",
        &format!(
            "Five camera moves 30 ms apart, then the camera stops; `build_s` is seconds from the stop; errors are \
             RMSE and largest difference (linear RGB clamped to [0, 1]) against an in-process {ref_spp}-spp render \
            ."
        ),
    );
    rep.table(|r| r.group == "session" && r.scene == "converge");
    Ok(())
}
