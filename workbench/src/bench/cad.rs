//! The `cad` group: the OCC models (real trimmed NURBS from Open CASCADE) traced exact, as the
//! file's own rational patches, beside the paper's bicubic conversion at 1e-6 of the diagonal:
//! import and build time, renderer memory, camera-ray throughput on 1 and 2 threads, and the
//! hit error of both against the subdivision-only reference on the exact surfaces.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use rayon::prelude::*;
use renderer::camera::Camera;
use renderer::glam::DVec3;
use renderer::intersect::IntersectSettings;
use renderer::trace_scene::{GeometrySettings, Hit, TraceScene};

use super::measure::{accuracy, primary_rays, throughput};
use super::report::{Report, Row};
use import::LoadOptions;
use import::iges::Conversion;

/// Timing rounds per form and thread count (see `run`).
const ROUNDS: usize = 5;

fn models() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/occ");
    ["bottle.igs", "bracket.igs", "carbody.igs", "holeplate.igs", "knob.igs"].iter().map(|f| root.join(f)).collect()
}

pub fn run(rep: &mut Report, quick: bool) -> anyhow::Result<()> {
    let (w, h) = if quick { (80, 60) } else { (160, 120) };
    let min_s = if quick { 0.1 } else { 1.0 };
    let models = models();
    let models = if quick { &models[..2] } else { &models[..] };
    for file in models {
        let name = file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let load = |conversion, tolerance| -> anyhow::Result<(import::Loaded, f64)> {
            let t0 = Instant::now();
            let l = import::load_with(file, &LoadOptions { tolerance, conversion, ..Default::default() })
                .with_context(|| format!("bench model {}", file.display()))?;
            Ok((l, t0.elapsed().as_secs_f64()))
        };
        let (exact, exact_load) = load(Conversion::Exact, 1e-4)?;
        // Rays: a pinhole grid viewing the model's box obliquely, the same for every setting.
        let ts = TraceScene::build(&exact.scene, &GeometrySettings::default());
        let cam = Camera::framing(&ts.bounds, DVec3::new(1.0, 0.7, 1.3), DVec3::Y, 40.0);
        let rays = primary_rays(&cam, w, h);
        let reference: Vec<Option<Hit>> = {
            let s = GeometrySettings { intersect: IntersectSettings::reference(), ..Default::default() };
            let r = TraceScene::build(&exact.scene, &s);
            rays.par_iter().map(|ray| r.intersect(ray)).collect()
        };
        eprintln!("cad/{name}: {} exact patches, {} rays", exact.scene.patches.len(), rays.len());
        let bicubic = load(Conversion::Bicubic, 1e-6)?;
        let setups: Vec<_> =
            [((exact, exact_load), "exact", "rational pieces"), (bicubic, "bicubic", "1e-6 of the diagonal")]
                .into_iter()
                .map(|((loaded, load_s), method, setting)| {
                    let t0 = Instant::now();
                    let ts = TraceScene::build(&loaded.scene, &GeometrySettings::default());
                    let build = t0.elapsed().as_secs_f64();
                    let acc = accuracy(&ts, &rays, &reference);
                    (loaded, load_s, method, setting, ts, build, acc)
                })
                .collect();
        for threads in [1, 2] {
            // The two forms timed in turns, the best of ROUNDS each: a slow spell of the
            // machine then cannot fall on one form only.
            let mut best = vec![0.0f64; setups.len()];
            for _ in 0..ROUNDS {
                for (b, (.., ts, _, _)) in best.iter_mut().zip(&setups) {
                    let (mr, _) = throughput(threads, &rays, min_s / ROUNDS as f64, |r| ts.intersect(r).is_some())?;
                    *b = b.max(mr);
                }
            }
            for ((loaded, load_s, method, setting, ts, build, acc), mr) in setups.iter().zip(best) {
                rep.rows.push(Row {
                    group: "cad".into(),
                    scene: name.clone(),
                    method: (*method).into(),
                    setting: format!("{setting}; load {load_s:.3} s"),
                    threads: Some(threads),
                    mrays_per_s: Some(mr),
                    build_s: Some(*build),
                    memory_bytes: Some(ts.stats.memory_bytes),
                    primitives: Some(loaded.scene.patches.len()),
                    max_error: Some(acc.max_error),
                    rms_error: Some(acc.rms_error),
                    mismatches: Some(acc.mismatches),
                    rays: Some(acc.rays),
                    avg_newton_steps: Some(acc.avg_newton_steps),
                    fallback_share: Some(acc.fallback_share),
                });
            }
        }
    }
    rep.section(
        "CAD models: exact against bicubic",
        &format!(
            "The OCC models imported exact (the default) and as the paper's bicubics at 1e-6 of the diagonal, \
             without the model cache (load: IGES to scene); {w}x{h} camera rays, closest hit; errors are \
             distances from the subdivision-only reference on the exact surfaces (a mismatch: hit where the \
             reference misses, or the reverse). Primitives are patches."
        ),
    );
    rep.table(|r| r.group == "cad");
    Ok(())
}
