//! `freeform render`: a still through a render session, on the local threads and on any
//! worker processes (`--workers N` local ones, `--worker-cmd 'ssh HOST freeform worker'`).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use clap::Args;
use renderer::integrator::Integrator;
use renderer::render::scene_camera;
use renderer::session::{RenderSession, SessionConfig, SessionSettings, WorkerCommand};
use renderer::tonemap::{Operator, ToneMap};

use crate::{load_scene_with, output::write_image, progress};

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// Scene file (.toml), Bézier patch text file or OBJ mesh; none: the built-in teapot scene.
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub model: crate::ModelArgs,
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    #[arg(long, default_value_t = 480)]
    pub height: u32,
    /// Samples per pixel (jittered, reproducible).
    #[arg(long, default_value_t = 4)]
    pub spp: u32,
    /// Samples each pass adds (default: all in one pass). The image does not depend on it.
    #[arg(long)]
    pub spp_per_pass: Option<u32>,
    /// Output image: .png (sRGB) or .exr (linear).
    #[arg(long, default_value = "render.png")]
    pub out: PathBuf,
    /// Local worker processes to start (`freeform worker`), beside this process's threads.
    #[arg(long, default_value_t = 0)]
    pub workers: usize,
    /// Threads of each local worker process (default: all cores).
    #[arg(long)]
    pub worker_threads: Option<usize>,
    /// A command that starts a worker, e.g. 'ssh render7 freeform worker' (repeatable).
    #[arg(long = "worker-cmd", value_name = "COMMAND")]
    pub worker_cmd: Vec<String>,
    /// Threads of this process that trace too (default: all cores; 0: only the workers).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Seconds a worker may stay silent with tiles in flight before it is dropped.
    #[arg(long, default_value_t = 30.0)]
    pub worker_timeout: f64,
    /// Tone mapping of the PNG: auto (filmic with automatic exposure under an HDR
    /// environment, else linear), linear, log (the paper's), reinhard or filmic. EXR output
    /// stays linear.
    #[arg(long, default_value = "auto")]
    pub tonemap: String,
    /// Exposure in stops, before the tone mapping.
    #[arg(long, default_value_t = 0.0)]
    pub exposure: f32,
    /// Interleaved sampling of the environment light over blocks of 3x3 or 5x5 pixels with
    /// the discontinuity buffer (paper 4.2); 0: off. The filter fades as samples accumulate.
    #[arg(long, default_value_t = 0, value_parser = parse_interleave)]
    pub interleave: u32,
    /// With --interleave: camera rays per sample on pixels at a discontinuity (an edge of
    /// depth, normal or material), 1 to 16; the edges' sampling noise, which the filter
    /// leaves, falls for a few percent more rays.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=16))]
    pub edge_rays: u32,
    /// direct: the paper's shading (lights, environment samples, mirror and glass paths);
    /// path: path tracing with next-event estimation and MIS, the light that bounces between
    /// surfaces included (no interleaving).
    #[arg(long, default_value = "direct", value_parser = parse_integrator)]
    pub integrator: Integrator,
    #[command(flatten)]
    pub analysis: crate::analysis_args::AnalysisArgs,
}

fn parse_integrator(s: &str) -> Result<Integrator, String> {
    Integrator::from_name(s).ok_or_else(|| format!("`{s}`: the integrator is direct or path"))
}

fn parse_interleave(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(b) if renderer::interleave::valid_block(b) => Ok(b),
        _ => Err(format!("`{s}`: the block size is 0 (off), 3 or 5")),
    }
}

/// The tone mapping `--tonemap` and `--exposure` ask for.
pub fn tone_map(a: &RenderArgs, hdr_scene: bool) -> anyhow::Result<ToneMap> {
    let (operator, auto_exposure) = match a.tonemap.as_str() {
        "auto" if hdr_scene => (Operator::Filmic, true),
        "auto" | "linear" => (Operator::Linear, false),
        "log" => (Operator::Logarithmic { white: 100.0 }, true),
        "reinhard" => (Operator::Reinhard { white: 8.0 }, true),
        "filmic" => (Operator::Filmic, true),
        other => bail!("unknown tone mapping `{other}`; use auto, linear, log, reinhard or filmic"),
    };
    if !a.exposure.is_finite() {
        bail!("--exposure must be a finite number of stops");
    }
    Ok(ToneMap { operator, exposure_ev: a.exposure, auto_exposure })
}

/// The worker commands `--workers` and `--worker-cmd` ask for.
pub fn worker_commands(a: &RenderArgs) -> anyhow::Result<Vec<WorkerCommand>> {
    let mut out = Vec::new();
    if a.workers > 0 {
        let exe = std::env::current_exe().context("cannot find the freeform binary to start workers")?;
        let mut args = vec!["worker".to_string()];
        if let Some(t) = a.worker_threads {
            args.extend(["--threads".to_string(), t.to_string()]);
        }
        let cmd = WorkerCommand { program: exe.to_string_lossy().into_owned(), args };
        out.extend(std::iter::repeat_n(cmd, a.workers));
    }
    for t in &a.worker_cmd {
        out.push(WorkerCommand::parse(t)?);
    }
    Ok(out)
}

pub fn run(a: &RenderArgs) -> anyhow::Result<()> {
    if a.width == 0 || a.height == 0 || a.width > 1 << 15 || a.height > 1 << 15 {
        bail!("the image size {}x{} is out of range (1 to 32768)", a.width, a.height);
    }
    if !(a.worker_timeout > 0.0 && a.worker_timeout.is_finite()) {
        bail!("--worker-timeout must be a positive number of seconds");
    }
    if a.spp == 0 {
        bail!("--spp must be at least 1");
    }
    // About 100 bytes a pixel (film, accumulation, tiles in flight, the image written).
    let need = a.width as u64 * a.height as u64 * 100;
    renderer::memory::check(need, || format!("a {}x{} image", a.width, a.height))?;
    let t_load = Instant::now();
    let mut scene = load_scene_with(a.scene.as_deref(), &a.model)?;
    let load = t_load.elapsed().as_secs_f64();
    let mut tone = tone_map(a, scene.shading.environment.is_some())?;
    let analysis = a.analysis.analysis()?;
    scene.validate()?;
    let t0 = Instant::now();
    let ts = crate::trace_scene(&scene, &a.model)?;
    let build = t0.elapsed().as_secs_f64();
    let camera = scene_camera(&scene);
    // An analysis shows display colours, by the direct mode's camera rays only.
    let analysis = analysis.map(|x| x.resolve(&ts, &camera, a.width, a.height));
    let integrator = if analysis.is_some() { Integrator::Direct } else { a.integrator };
    if analysis.is_some() {
        scene.shading.analysis = analysis;
        tone = ToneMap { operator: Operator::Linear, exposure_ev: 0.0, auto_exposure: false };
    }
    let spp = a.spp;
    let settings = SessionSettings {
        samples_per_pass: a.spp_per_pass.unwrap_or(spp).clamp(1, spp),
        preview: false,
        interleave: a.interleave,
        edge_rays: a.edge_rays,
        integrator,
        ..SessionSettings::new(a.width, a.height, spp)
    };
    let config = SessionConfig {
        local_threads: a.threads.unwrap_or_else(rayon::current_num_threads),
        workers: worker_commands(a)?,
        stall_timeout: Duration::from_secs_f64(a.worker_timeout),
        echo_log: true,
        ..SessionConfig::default()
    };
    let (stats, (tiles, passes)) = (ts.stats, (settings.tiles() as u64, settings.passes() as u64));
    let t1 = Instant::now();
    let session = RenderSession::start(Arc::new(scene), Arc::new(ts), camera, settings, config)?;
    let pb = progress::bar(tiles * passes, "rendering");
    let view = loop {
        if let Some(v) = session.wait_converged(Duration::from_millis(100)) {
            break v;
        }
        let st = session.stats();
        pb.set_position(st.tiles_done);
        if !st.workers.is_empty() && st.workers_alive() == 0 {
            pb.finish_and_clear();
            bail!("every worker was dropped; the image cannot finish (see the log above)");
        }
    };
    pb.finish_and_clear();
    let secs = t1.elapsed().as_secs_f64();
    let st = session.stop();
    let mut film = view.to_film();
    if let Some(legend) = analysis.as_ref().and_then(|x| crate::analysis_args::draw_legend(&mut film, x)) {
        eprintln!("{legend}");
    }
    write_image(&film, &a.out, &tone)?;
    eprintln!(
        "{}: {}x{} at {} spp ({}); {} patches -> {} sub-patches, {} triangles; load {load:.3} s, build {:.3} s, render {:.3} s ({:.2} Mrays/s primary); peak memory {}",
        a.out.display(),
        a.width,
        a.height,
        spp,
        if analysis.is_some() { "analysis" } else { integrator.name() },
        stats.patches,
        stats.subpatches,
        stats.triangles,
        build,
        secs,
        st.rays_per_second / 1e6,
        crate::import_cmd::peak_memory_mb().map_or_else(|| "n/a".into(), |m| format!("{m:.0} MB")),
    );
    for w in st.workers.iter().filter(|w| w.tiles > 0 || w.dropped.is_some()) {
        eprintln!(
            "  {}: {} tiles, {:.2} Msamples/s{}",
            w.label,
            w.tiles,
            w.samples_per_second / 1e6,
            w.dropped.as_ref().map(|d| format!(", dropped: {d}")).unwrap_or_default()
        );
    }
    Ok(())
}
