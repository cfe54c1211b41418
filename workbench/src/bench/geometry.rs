//! The `geometry` group: BVH build, primary- and shadow-ray throughput and hit accuracy of
//! direct patch tracing across sub-patch refinement and Newton tolerance, beside the same
//! patches tessellated and traced as triangles.

use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;
use renderer::camera::Camera;
use renderer::geometry::subpatch::Subdivision;
use renderer::geometry::tessellate::tessellate;
use renderer::glam::DVec3;
use renderer::intersect::IntersectSettings;
use renderer::scene::{Scene, SceneTriangle};
use renderer::trace_scene::{Departure, GeometrySettings, Hit, TraceScene};

use super::measure::{Accuracy, accuracy, primary_rays, throughput};
use super::report::{Report, Row, Series, plot};
use super::scenes;
use crate::progress;

struct Case {
    name: &'static str,
    scene: Scene,
    camera: Camera,
}

fn tessellated(scene: &Scene, n: u32) -> Scene {
    let mut tris = Vec::new();
    for p in &scene.patches {
        tessellate(&p.patch, n, &mut tris);
    }
    Scene::from(renderer::scene::Geometry {
        patches: Vec::new(),
        triangles: tris.into_iter().map(|tri| SceneTriangle { tri, normals: None, uv: None, material: 0 }).collect(),
        ..Default::default()
    })
}

/// The row of one configuration measured on `threads` threads.
#[allow(clippy::too_many_arguments)]
fn measured(
    scene: &str,
    method: &str,
    setting: &str,
    threads: usize,
    mrays: f64,
    build: f64,
    ts: &TraceScene,
    primitives: usize,
    acc: &Accuracy,
) -> Row {
    let patch_stats = acc.avg_newton_steps > 0.0;
    Row {
        group: "geometry".into(),
        scene: scene.into(),
        method: method.into(),
        setting: setting.into(),
        threads: Some(threads),
        mrays_per_s: Some(mrays),
        build_s: Some(build),
        memory_bytes: Some(ts.stats.memory_bytes),
        primitives: Some(primitives),
        max_error: Some(acc.max_error),
        rms_error: Some(acc.rms_error),
        mismatches: Some(acc.mismatches),
        rays: Some(acc.rays),
        avg_newton_steps: patch_stats.then_some(acc.avg_newton_steps),
        fallback_share: patch_stats.then_some(acc.fallback_share),
    }
}

fn subdivision_label(s: &Subdivision) -> String {
    match s {
        Subdivision::Flatness { tolerance, .. } => format!("flat {tolerance}"),
        Subdivision::Fixed { level } => format!("fixed {level}"),
    }
}

pub fn run(rep: &mut Report, out: &Path, quick: bool) -> anyhow::Result<()> {
    let large_patches = if quick { 10_000 } else { 100_000 };
    let (teapot, large) = (scenes::teapot()?, scenes::large(large_patches)?);
    let cases = [
        Case { name: "teapot", camera: scenes::teapot_camera(&teapot), scene: teapot },
        Case { name: "large", camera: scenes::large_camera(&large), scene: large },
    ];
    let (w, h) = if quick { (320, 240) } else { (640, 480) };
    let (rw, rh) = if quick { (80, 60) } else { (160, 120) };
    let min_s = if quick { 0.1 } else { 0.5 };
    let threads: &[usize] = &[1, 2];
    let mut direct_curves: Vec<Series> = Vec::new();
    let mut tess_curves: Vec<Series> = Vec::new();
    for case in &cases {
        let scene = &case.scene;
        let cam = case.camera;
        let rays = primary_rays(&cam, w, h);
        let ref_rays = primary_rays(&cam, rw, rh);
        let diag = scene.bounds().diagonal();
        eprintln!(
            "geometry/{}: {} patches, reference hits for {} rays",
            case.name,
            scene.patches.len(),
            ref_rays.len()
        );
        let reference = {
            let s = GeometrySettings { intersect: IntersectSettings::reference(), ..Default::default() };
            let ts = TraceScene::build(scene, &s);
            let refs: Vec<Option<Hit>> = ref_rays.par_iter().map(|r| ts.intersect(r)).collect();
            refs
        };
        // Shadow rays: from the primary hits of the default settings towards a key light.
        let light = (DVec3::new(0.4, 1.0, 0.3)).normalize();
        let shadow_rays: Vec<Departure> = {
            let ts = TraceScene::build(scene, &GeometrySettings::default());
            rays.par_iter()
                .filter_map(|r| ts.intersect(r))
                .map(|hit| {
                    let n = ts.surface(&hit).geometric_normal;
                    let n = if n.dot(light) < 0.0 { -n } else { n };
                    ts.leave(&hit, n, light, f64::INFINITY)
                })
                .collect()
        };

        // Direct: sub-patch refinement at the default tolerance, then a tolerance sweep.
        let mut configs: Vec<(String, GeometrySettings)> = Vec::new();
        // The large scene skips the settings that need gigabytes (millions of sub-patches).
        let large = case.name == "large";
        let subdivisions: Vec<Subdivision> = if quick {
            vec![Subdivision::default(), Subdivision::Fixed { level: 2 }]
        } else {
            let mut v = vec![
                Subdivision::Fixed { level: 0 },
                Subdivision::Fixed { level: 1 },
                Subdivision::Fixed { level: 2 },
                Subdivision::Flatness { tolerance: 0.05, max_cone_degrees: 60.0, max_depth: 6 },
                Subdivision::default(),
            ];
            if !large {
                v.push(Subdivision::Fixed { level: 3 });
                v.push(Subdivision::Flatness { tolerance: 0.005, max_cone_degrees: 30.0, max_depth: 8 });
            }
            v
        };
        for sd in &subdivisions {
            configs.push((
                format!("{} tol 1e-10", subdivision_label(sd)),
                GeometrySettings { subdivision: *sd, ..Default::default() },
            ));
        }
        let tolerances: &[f64] = match (quick, large) {
            (true, _) => &[1e-4, 1e-7],
            (false, false) => &[1e-2, 1e-3, 1e-4, 1e-6, 1e-8, 1e-12],
            (false, true) => &[1e-3, 1e-6],
        };
        for &tol in tolerances {
            let s = GeometrySettings {
                intersect: IntersectSettings { newton_tolerance: tol, ..Default::default() },
                ..Default::default()
            };
            configs.push((format!("{} tol {tol:e}", subdivision_label(&s.subdivision)), s));
        }
        let mut direct = Series { label: format!("{}: direct (tolerance sweep)", case.name), points: Vec::new() };
        let pb = progress::bar(configs.len() as u64, case.name);
        for (label, s) in &configs {
            let t0 = Instant::now();
            let ts = TraceScene::build(scene, s);
            let build = t0.elapsed().as_secs_f64();
            let acc = accuracy(&ts, &ref_rays, &reference);
            for &th in threads {
                let (mr, _) = throughput(th, &rays, min_s, |r| ts.intersect(r).is_some())?;
                rep.rows.push(measured(case.name, "direct", label, th, mr, build, &ts, ts.stats.subpatches, &acc));
                if th == 2 && s.subdivision == Subdivision::default() {
                    direct.points.push((acc.rms_error.max(1e-16 * diag), mr));
                }
                if *s == GeometrySettings::default() {
                    let (sr, _) = throughput(th, &shadow_rays, min_s, |r| ts.occluded_departing(r))?;
                    rep.rows.push(Row {
                        group: "geometry".into(),
                        scene: case.name.into(),
                        method: "direct shadow".into(),
                        setting: label.clone(),
                        threads: Some(th),
                        mrays_per_s: Some(sr),
                        rays: Some(shadow_rays.len()),
                        ..Default::default()
                    });
                }
            }
            pb.inc(1);
        }
        pb.finish_and_clear();
        direct_curves.push(direct);

        // The baseline: the same patches tessellated uniformly, traced as triangles.
        let levels: &[u32] = match (case.name, quick) {
            (_, true) => &[2, 8],
            ("teapot", false) => &[2, 4, 8, 16, 32, 64],
            _ => &[1, 2, 4],
        };
        let mut tess = Series { label: format!("{}: tessellated", case.name), points: Vec::new() };
        for &n in levels {
            let tscene = tessellated(scene, n);
            let t0 = Instant::now();
            let ts = TraceScene::build(&tscene, &GeometrySettings::default());
            let build = t0.elapsed().as_secs_f64();
            let acc = accuracy(&ts, &ref_rays, &reference);
            for &th in threads {
                let (mr, _) = throughput(th, &rays, min_s, |r| ts.intersect(r).is_some())?;
                let setting = format!("{n}x{n} per patch");
                rep.rows.push(measured(
                    case.name,
                    "tessellated",
                    &setting,
                    th,
                    mr,
                    build,
                    &ts,
                    ts.stats.triangles,
                    &acc,
                ));
                if th == 2 {
                    tess.points.push((acc.rms_error.max(1e-16 * diag), mr));
                }
            }
        }
        tess_curves.push(tess);
        let text = format!(
            "{} patches, scene diagonal {diag:.3}; throughput on {w}x{h} primary rays (closest hit, no shading; \
             {:.0}% of them hit), and on shadow rays from those hits towards a directional light; \
             errors over {} reference rays (distance of the hit point from the reference's; a mismatch is a \
             hit where the reference misses or the reverse).",
            scene.patches.len(),
            100.0 * shadow_rays.len() as f64 / rays.len() as f64,
            ref_rays.len()
        );
        rep.section(&format!("Geometry: {}", case.name), &text);
        let name = case.name;
        rep.table(|r| r.group == "geometry" && r.scene == name);
    }
    let mut series = direct_curves;
    series.extend(tess_curves);
    plot(
        &out.join("geometry_speed_vs_error.png"),
        "Primary rays, 2 threads: speed against error",
        "RMS hit error (scene units; a hit on another surface counts its distance)",
        "Mrays/s",
        &series,
    )?;
    rep.markdown.push_str("![speed against error](geometry_speed_vs_error.png)\n");
    Ok(())
}
