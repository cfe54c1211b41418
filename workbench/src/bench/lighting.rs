//! The `lighting` group: the speed-against-error curve of the environment lighting. Image
//! RMSE against a long unfiltered reference as a function of samples per pixel (1 to 32) and of
//! time, with every pixel on its own light samples and with interleaved sampling plus the
//! discontinuity buffer (paper 4.2) over 3x3 and 5x5 blocks, and the 3x3 filter with
//! [`EDGE_RAYS`] camera rays per sample at discontinuities; and the frame time at 640x480 of
//! the exterior scene (car paint, glass, HDR map) at 4 samples per pixel. And the interiors
//! (issue 22): RMSE against a 4096-spp path-traced reference for 1 to 256 spp and time, the
//! path-traced mode against the direct mode.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use renderer::camera::Camera;
use renderer::integrator::Integrator;
use renderer::interleave::on_discontinuity;
use renderer::render::{scene_camera, scene_camera_in};
use renderer::scene::Scene;
use renderer::session::{FilmView, RenderSession, SessionConfig, SessionSettings};
use renderer::trace_scene::{GeometrySettings, TraceScene};

use super::report::{Report, Row, Series, plot};
use super::session::rmse;

const TIMEOUT: Duration = Duration::from_secs(1200);
/// Light samples per camera sample in every run.
const LIGHT_SAMPLES: u32 = 8;
/// Camera rays per sample at discontinuity pixels in the edge-sampled runs.
const EDGE_RAYS: u32 = 2;

pub(super) fn exterior() -> anyhow::Result<Scene> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/exterior.toml");
    let mut s = import::load(&p).with_context(|| format!("bench scene {}", p.display()))?.scene;
    if let Some(e) = s.shading.environment.as_mut() {
        e.samples = LIGHT_SAMPLES;
    }
    Ok(s)
}

/// One converged frame, its seconds (best of `rounds`, the cores being shared) and the
/// camera rays it traced.
fn frame(
    scene: &Arc<Scene>,
    ts: &Arc<TraceScene>,
    cam: Camera,
    settings: SessionSettings,
    rounds: usize,
) -> anyhow::Result<(FilmView, f64, u64)> {
    let mut best: Option<(FilmView, f64, u64)> = None;
    for _ in 0..rounds {
        let t0 = Instant::now();
        let session = RenderSession::start(scene.clone(), ts.clone(), cam, settings, SessionConfig::default())?;
        let v = session.wait_converged(TIMEOUT).context("the frame did not converge")?;
        let secs = t0.elapsed().as_secs_f64();
        session.stop();
        let s = settings;
        let mut rays = (s.width * s.height * s.samples_per_pixel) as u64;
        if s.interleave > 1 && s.edge_rays > 1 {
            let edges = (0..s.width * s.height)
                .filter(|i| on_discontinuity(&v.aux, s.width, s.height, i % s.width, i / s.width))
                .count() as u64;
            rays += edges * (s.edge_rays - 1) as u64 * s.samples_per_pixel as u64;
        }
        if best.as_ref().is_none_or(|b| secs < b.1) {
            best = Some((v, secs, rays));
        }
    }
    best.context("no run")
}

fn settings(w: u32, h: u32, spp: u32, interleave: u32) -> SessionSettings {
    SessionSettings { samples_per_pass: spp.min(8), preview: false, interleave, ..SessionSettings::new(w, h, spp) }
}

/// The methods compared: label, block size, camera rays per sample at discontinuities.
const METHODS: [(&str, u32, u32); 4] = [
    ("unfiltered", 0, 1),
    ("interleaved 3x3 + filter", 3, 1),
    ("interleaved 5x5 + filter", 5, 1),
    ("interleaved 3x3 + filter, 2 rays at edges", 3, EDGE_RAYS),
];

pub fn run(rep: &mut Report, out: &Path, quick: bool) -> anyhow::Result<()> {
    let scene = Arc::new(exterior()?);
    let ts = Arc::new(TraceScene::build(&scene, &GeometrySettings::default()));
    let cam = scene_camera(&scene);
    let (w, h, ref_spp) = if quick { (80, 60, 64) } else { (160, 120, 512) };
    let (reference, ref_secs, _) = frame(&scene, &ts, cam, settings(w, h, ref_spp, 0), 1)?;
    let spps: &[u32] = if quick { &[1, 4, 16] } else { &[1, 2, 4, 8, 16, 32] };
    let rounds = if quick { 1 } else { 2 };
    let mut curves = Vec::new();
    let mut at = std::collections::HashMap::new();
    for (label, interleave, edge_rays) in METHODS {
        let mut by_spp = Series { label: label.into(), points: Vec::new() };
        let mut by_time = Series { label: label.into(), points: Vec::new() };
        for &spp in spps {
            let s = SessionSettings { edge_rays, ..settings(w, h, spp, interleave) };
            let (v, secs, rays) = frame(&scene, &ts, cam, s, rounds)?;
            let (e, m) = rmse(&v.pixels, &reference.pixels);
            at.insert((interleave, edge_rays, spp), (e, secs, rays));
            by_spp.points.push((spp as f64, e));
            by_time.points.push((secs, e));
            rep.rows.push(Row {
                group: "lighting".into(),
                scene: "exterior".into(),
                method: label.into(),
                setting: format!("{w}x{h}, {spp} spp x {LIGHT_SAMPLES} light samples"),
                threads: Some(rayon::current_num_threads()),
                mrays_per_s: Some(rays as f64 / secs / 1e6),
                build_s: Some(secs),
                max_error: Some(m),
                rms_error: Some(e),
                rays: Some(rays as usize),
                ..Default::default()
            });
        }
        curves.push((by_spp, by_time));
    }
    let (spp_series, time_series): (Vec<Series>, Vec<Series>) = curves.into_iter().unzip();
    plot(
        &out.join("lighting_rmse_vs_spp.png"),
        "Lighting: RMSE against spp",
        "samples per pixel",
        "RMSE",
        &spp_series,
    )?;
    plot(&out.join("lighting_rmse_vs_time.png"), "Lighting: RMSE against time", "seconds", "RMSE", &time_series)?;
    let target = |key: (u32, u32, u32), what: &str| match (at.get(&key), at.get(&(0, 1, 16))) {
        (Some(&(ef, tf, rf)), Some(&(eu, tu, ru))) => format!(
            "{what}: RMSE {ef:.4} against {eu:.4} ({}), time {:.0}% ({}), camera rays {:.0}%.",
            if ef <= eu { "met" } else { "missed" },
            100.0 * tf / tu,
            if tf <= 0.4 * tu { "met" } else { "missed" },
            100.0 * rf as f64 / ru as f64
        ),
        _ => String::new(),
    };
    let target = format!(
        "Target (4 interleaved spp + filter: RMSE at most that of 16 unfiltered spp in at most 40% of their time): \
         {} {} {}",
        target((3, 1, 4), "3x3"),
        target((5, 1, 4), "5x5"),
        target((3, EDGE_RAYS, 4), "3x3 with 2 rays a sample at discontinuities")
    );
    // The interactive case: one full frame at 640x480 and 4 spp.
    let (fw, fh) = if quick { (160, 120) } else { (640, 480) };
    for (label, interleave, edge_rays) in [METHODS[0], METHODS[1], METHODS[3]] {
        let s = SessionSettings { edge_rays, ..settings(fw, fh, 4, interleave) };
        let (v, secs, rays) = frame(&scene, &ts, cam, s, rounds)?;
        let bad = v.pixels.iter().filter(|p| !p.is_finite()).count();
        rep.rows.push(Row {
            group: "lighting".into(),
            scene: "exterior frame".into(),
            method: label.into(),
            setting: format!(
                "{fw}x{fh}, 4 spp x {LIGHT_SAMPLES} light samples, paint + glass; {bad} non-finite pixels"
            ),
            threads: Some(rayon::current_num_threads()),
            mrays_per_s: Some(rays as f64 / secs / 1e6),
            build_s: Some(secs),
            rays: Some(rays as usize),
            ..Default::default()
        });
    }
    rep.section(
        "Lighting: speed against error",
        &format!(
            "scenes/exterior.toml (IGES hood in car paint, IGES lens in thin glass, ground, HDR map) with \
             {LIGHT_SAMPLES} light samples per camera sample. RMSE of linear RGB clamped to [0, 1] against \
             {ref_spp} unfiltered spp ({ref_secs:.1} s); `build_s` is the frame's seconds (session start to \
             converged, best of {rounds}); `rays` counts camera rays (with 2 rays at edges, a sample of a pixel on a \
             discontinuity takes 2) and `mrays_per_s` is millions of them per second. {target}"
        ),
    );
    rep.table(|r| r.group == "lighting" && !INTERIORS.iter().any(|(n, _)| r.scene == *n));
    interiors(rep, out, quick)
}

/// The interior scenes of the path-traced rows, and the exposure their RMSE is taken at
/// (the one their README renders use: the BTF scene's HDR map is bright).
const INTERIORS: [(&str, f32); 2] = [("interior", 1.0), ("btf_interior", 0.353_553_4)];
/// Bump when the path tracer's answer changes, so cached references are traced again.
const REFERENCE_VERSION: u32 = 1;

fn interior(name: &str) -> anyhow::Result<(Scene, u64)> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../scenes/{name}.toml"));
    let text = std::fs::read(&p).with_context(|| format!("bench scene {}", p.display()))?;
    let s = import::load(&p).with_context(|| format!("bench scene {}", p.display()))?.scene;
    Ok((s, renderer::session::wire::content_hash(&text)))
}

/// The path-traced reference of `name` at `w x h` and `spp`, from the cache under `out`
/// when one was traced from the same scene file by the same path tracer, else traced (and
/// cached). Returns the pixels and the seconds it took to trace (`None`: from the cache).
#[allow(clippy::too_many_arguments)]
fn reference(
    out: &Path,
    name: &str,
    hash: u64,
    scene: &Arc<Scene>,
    ts: &Arc<TraceScene>,
    cam: Camera,
    (w, h, spp): (u32, u32, u32),
) -> anyhow::Result<(Vec<glam::Vec3>, Option<f64>)> {
    let dir = out.join("reference");
    let file = dir.join(format!("{name}_path_{w}x{h}_{spp}spp.bin"));
    let key = format!("freeform path reference v{REFERENCE_VERSION} {hash:016x} {w}x{h} {spp}\n");
    if let Ok(bytes) = std::fs::read(&file)
        && let Some(body) = bytes.strip_prefix(key.as_bytes())
        && body.len() == (w * h * 12) as usize
    {
        let px = body
            .chunks_exact(12)
            .map(|c| {
                let f = |k: usize| f32::from_le_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]);
                glam::Vec3::new(f(0), f(4), f(8))
            })
            .collect();
        return Ok((px, None));
    }
    let s = SessionSettings { samples_per_pass: 64, ..path_settings(w, h, spp) };
    let (v, secs, _) = frame(scene, ts, cam, s, 1)?;
    let mut bytes = key.into_bytes();
    for p in &v.pixels {
        for c in p.to_array() {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    std::fs::write(&file, bytes).with_context(|| format!("writing {}", file.display()))?;
    Ok((v.pixels, Some(secs)))
}

fn path_settings(w: u32, h: u32, spp: u32) -> SessionSettings {
    SessionSettings { integrator: Integrator::Path, ..settings(w, h, spp, 0) }
}

/// The interiors (issue 22): RMSE against a long path-traced reference of the path-traced
/// mode and of the direct mode, which converges to an image without the light that bounces
/// between surfaces, for 1 to 256 spp, with the time each frame took.
fn interiors(rep: &mut Report, out: &Path, quick: bool) -> anyhow::Result<()> {
    let (w, h, ref_spp) = if quick { (80, 60, 256) } else { (160, 120, 4096) };
    let spps: &[u32] = if quick { &[1, 4, 16] } else { &[1, 4, 16, 64, 256] };
    let rounds = if quick { 1 } else { 2 };
    let mut notes = Vec::new();
    for (name, exposure) in INTERIORS {
        let (scene, hash) = interior(name)?;
        let scene = Arc::new(scene);
        let ts = Arc::new(TraceScene::build(&scene, &GeometrySettings::default()));
        let cam = scene_camera_in(&scene, w as f64 / h as f64);
        let (want, ref_secs) = reference(out, name, hash, &scene, &ts, cam, (w, h, ref_spp))?;
        let scaled = |px: &[glam::Vec3]| px.iter().map(|p| *p * exposure).collect::<Vec<_>>();
        let want = scaled(&want);
        notes.push(format!(
            "{name}: reference {}",
            ref_secs.map_or_else(|| "from the cache".to_string(), |t| format!("traced in {t:.0} s"))
        ));
        let mut curves = Vec::new();
        for (label, integrator) in [("path traced", Integrator::Path), ("direct", Integrator::Direct)] {
            let mut by_spp = Series { label: format!("{name}, {label}"), points: Vec::new() };
            let mut by_time = Series { label: format!("{name}, {label}"), points: Vec::new() };
            for &spp in spps {
                let s = SessionSettings { integrator, ..settings(w, h, spp, 0) };
                let (v, secs, rays) = frame(&scene, &ts, cam, s, rounds)?;
                let (e, m) = rmse(&scaled(&v.pixels), &want);
                by_spp.points.push((spp as f64, e));
                by_time.points.push((secs, e));
                rep.rows.push(Row {
                    group: "lighting".into(),
                    scene: name.into(),
                    method: label.into(),
                    setting: format!("{w}x{h}, {spp} spp; reference: path traced, {ref_spp} spp"),
                    threads: Some(rayon::current_num_threads()),
                    mrays_per_s: Some(rays as f64 / secs / 1e6),
                    build_s: Some(secs),
                    max_error: Some(m),
                    rms_error: Some(e),
                    rays: Some(rays as usize),
                    ..Default::default()
                });
            }
            curves.push((by_spp, by_time));
        }
        let (spp_series, time_series): (Vec<Series>, Vec<Series>) = curves.into_iter().unzip();
        plot(
            &out.join(format!("lighting_{name}_rmse_vs_spp.png")),
            &format!("{name}: RMSE against spp (path-traced reference)"),
            "samples per pixel",
            "RMSE",
            &spp_series,
        )?;
        plot(
            &out.join(format!("lighting_{name}_rmse_vs_time.png")),
            &format!("{name}: RMSE against time"),
            "seconds",
            "RMSE",
            &time_series,
        )?;
    }
    rep.section(
        "Lighting: the interiors, path traced against direct",
        &format!(
            "scenes/interior.toml (point lights, Phong, a mirror-polished IGES bracket) and \
             scenes/btf_interior.toml (BTF leather, wood and cloth under an HDR map and a point light) at {w}x{h} \
             (small, so that the {ref_spp}-spp path-traced reference stays within reach of 2 cores; it is cached \
             under `reference/` in the output directory, keyed by the scene file and the tracer's version). RMSE of \
             linear RGB, times the exposure the README renders use (1 and 2^-1.5) and clamped to [0, 1]; \
             `build_s` is the frame's seconds (best of {rounds}), `rays` camera samples. The direct mode converges \
             to an image without the interreflected light, so its RMSE levels off at that bias. The reference \
             shares its first samples with the path-traced frames (each pixel's sequence is the same): at 256 spp \
             1/16 of it, which lowers their RMSE by about 6%. {}.",
            notes.join("; ")
        ),
    );
    rep.table(|r| r.group == "lighting" && INTERIORS.iter().any(|(n, _)| r.scene == *n));
    Ok(())
}
