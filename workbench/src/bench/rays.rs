//! The `rays` group: freeform's exact surfaces on camera, random and shadow rays of every OCC
//! model and shared IGES file, on 1 thread and all, each row with its error against the
//! subdivision-only reference; beside them, in the same run, Embree 4 on OpenCASCADE's 1e-5
//! mesh of the same model tracing the same ray files (`../shared/tools/embree_anchor.py`,
//! when it is found: a measuring tool, not a dependency). The ray files are written to
//! `DIR/rays/` for anyone to rerun either side.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Context;
use rayon::prelude::*;
use renderer::camera::Camera;
use renderer::glam::DVec3;
use renderer::intersect::IntersectSettings;
use renderer::math::Ray;
use renderer::sampling::mix64;
use renderer::trace_scene::{Departure, GeometrySettings, Hit, TraceScene};
use renderer::trim::TrimState;

use super::measure::{accuracy, primary_rays, throughput};
use super::report::{Report, Row};
use import::LoadOptions;

/// Camera rays: the cad group's 160 x 120 oblique view; the same number of random rays.
const W: u32 = 160;
const H: u32 = 120;

fn models(quick: bool) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models");
    let mut files = Vec::new();
    for dir in ["occ", "iges"] {
        let mut here: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
            .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
            .unwrap_or_default();
        here.retain(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("igs") || e.eq_ignore_ascii_case("iges")));
        here.sort();
        files.extend(here);
    }
    if quick {
        files.truncate(2);
    }
    files
}

/// A uniform number in `[0, 1)` from a counter.
fn unit(seed: u64) -> f64 {
    (mix64(seed) >> 11) as f64 / (1u64 << 53) as f64
}

/// `n` rays from outside the model's bounding sphere, each aimed at a point of a surface kept
/// by its trims (a uniform sub-patch, a uniform parameter in it), from a uniform direction.
pub fn random_rays(ts: &TraceScene, n: usize) -> Vec<Ray> {
    let (c, r) = (ts.bounds.center(), ts.bounds.diagonal().max(f64::MIN_POSITIVE));
    let mut rays = Vec::with_capacity(n);
    let mut k = 0u64;
    while rays.len() < n && !ts.subpatches.is_empty() && k < 100 * n as u64 {
        let mut next = || {
            k += 1;
            unit(k)
        };
        let sub = &ts.subpatches[((next() * ts.subpatches.len() as f64) as usize).min(ts.subpatches.len() - 1)];
        let u = sub.u0 as f64 + next() * (sub.u1 - sub.u0) as f64;
        let v = sub.v0 as f64 + next() * (sub.v1 - sub.v0) as f64;
        if ts.trims.state(sub.patch as usize, u, v) == TrimState::Trimmed {
            continue;
        }
        let p = ts.patches[sub.patch as usize].eval(u, v);
        let (z, phi) = (2.0 * next() - 1.0, std::f64::consts::TAU * next());
        let s = (1.0 - z * z).max(0.0).sqrt();
        let o = c + DVec3::new(s * phi.cos(), s * phi.sin(), z) * (1.5 * r);
        rays.push(Ray::new(o, p - o));
    }
    rays
}

/// Shadow rays from the camera rays' hits towards a point light above and beside the model,
/// leaving each surface as the renderer's do ([`TraceScene::leave`], from the camera's side).
pub fn shadow_rays(ts: &TraceScene, camera: &[Ray], camera_hits: &[Option<Hit>]) -> Vec<Departure> {
    let (c, r) = (ts.bounds.center(), ts.bounds.diagonal());
    let light = c + DVec3::new(0.6, 1.0, 0.4) * r;
    camera
        .iter()
        .zip(camera_hits)
        .filter_map(|(ray, h)| {
            let h = h.as_ref()?;
            let n = ts.surface(h).geometric_normal;
            let side = if n.dot(ray.dir) > 0.0 { -n } else { n };
            let d = light - h.point;
            Some(ts.leave(h, side, d, 1.0 - 1e-9))
        })
        .collect()
}

fn write_rays(path: &Path, rays: &[Ray]) -> anyhow::Result<()> {
    let mut s = String::with_capacity(rays.len() * 120);
    for r in rays {
        let (o, d) = (r.origin, r.dir);
        let _ = writeln!(s, "{} {} {} {} {} {}", o.x, o.y, o.z, d.x, d.y, d.z);
    }
    std::fs::write(path, s).with_context(|| format!("cannot write {}", path.display()))
}

/// The anchor's interpreter and script: `FREEFORM_ANCHOR_PYTHON` and `FREEFORM_ANCHOR_SCRIPT`,
/// else the setup its header describes (`~/.venv-anchor`, `../shared/tools`).
fn anchor() -> Option<(PathBuf, PathBuf)> {
    let python = std::env::var_os("FREEFORM_ANCHOR_PYTHON")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join(".venv-anchor/bin/python")))?;
    let script = std::env::var_os("FREEFORM_ANCHOR_SCRIPT")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/tools/embree_anchor.py"));
    (python.is_file() && script.is_file()).then_some((python, script))
}

/// What the anchor printed: Mrays/s, triangles, mesh bytes, and its hit distance from ours
/// (max and rms relative to the diagonal) with the hit/miss disagreements.
#[derive(Debug, Default)]
struct AnchorRun {
    mrays: f64,
    triangles: usize,
    mesh_bytes: usize,
    max_rel: Option<f64>,
    rms_rel: Option<f64>,
    disagree: Option<usize>,
}

fn number_after(text: &str, key: &str) -> Option<f64> {
    let rest = &text[text.find(key)? + key.len()..];
    let tok: String =
        rest.trim_start().chars().take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | '-' | '+')).collect();
    tok.parse().ok()
}

fn run_anchor(python: &Path, script: &Path, model: &Path, rays: &Path, ours: &Path) -> anyhow::Result<AnchorRun> {
    let out = Command::new(python)
        .arg(script)
        .arg(model)
        .arg("--rays")
        .arg(rays)
        .arg("--against")
        .arg(ours)
        .output()
        .with_context(|| format!("cannot run {}", script.display()))?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() {
        anyhow::bail!("{} on {}: {}", script.display(), model.display(), String::from_utf8_lossy(&out.stderr).trim());
    }
    let line = |key: &str| text.lines().find(|l| l.contains(key)).unwrap_or("");
    let perf = line("Mrays/s");
    let mrays = perf
        .split_whitespace()
        .rev()
        .nth(1)
        .and_then(|t| t.parse().ok())
        .with_context(|| format!("no Mrays/s in the anchor's output: {text}"))?;
    let against = line("against freeform");
    Ok(AnchorRun {
        mrays,
        triangles: number_after(&text, "triangles").unwrap_or(0.0) as usize,
        mesh_bytes: (number_after(&text, "mesh about").unwrap_or(0.0) * 1e6) as usize,
        max_rel: number_after(against, "max"),
        rms_rel: number_after(against, "rms"),
        disagree: number_after(against, "hit only by freeform")
            .zip(number_after(against, "only by Embree"))
            .map(|(a, b)| (a + b) as usize),
    })
}

pub fn run(rep: &mut Report, out: &Path, quick: bool) -> anyhow::Result<()> {
    let min_s = if quick { 0.1 } else { 0.5 };
    let ray_dir = out.join("rays");
    std::fs::create_dir_all(&ray_dir).with_context(|| format!("cannot create {}", ray_dir.display()))?;
    let anchor = anchor();
    let all_threads = rayon::current_num_threads();
    let mut ratios = String::new();
    for file in models(quick) {
        let name = file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let loaded = import::load_with(&file, &LoadOptions { cache_dir: None, ..Default::default() })
            .with_context(|| format!("bench model {}", file.display()))?;
        let ts = TraceScene::build(&loaded.scene, &GeometrySettings::default());
        let reference = TraceScene::build(
            &loaded.scene,
            &GeometrySettings { intersect: IntersectSettings::reference(), ..Default::default() },
        );
        let cam = Camera::framing(&ts.bounds, DVec3::new(1.0, 0.7, 1.3), DVec3::Y, 40.0);
        let camera = primary_rays(&cam, W, H);
        let random = random_rays(&ts, (W * H) as usize);
        let camera_hits: Vec<Option<Hit>> = camera.par_iter().map(|r| ts.intersect(r)).collect();
        let departures = shadow_rays(&ts, &camera, &camera_hits);
        let shadow: Vec<Ray> = departures.iter().map(|d| d.ray).collect();
        eprintln!(
            "rays/{name}: {} patches, {} camera, {} random, {} shadow rays",
            ts.patches.len(),
            camera.len(),
            random.len(),
            shadow.len()
        );
        // The whole file name: the OCC `bracket.igs` and the shared `bracket.iges` are two models.
        let stem = name.replace('.', "_");
        let mut ours = [0.0; 2];
        for (k, (kind, rays)) in [("camera", &camera), ("random", &random), ("shadow", &shadow)].into_iter().enumerate()
        {
            let (acc, setting) = if kind == "shadow" {
                let mismatches =
                    departures.par_iter().filter(|d| ts.occluded_departing(d) != reference.occluded(&d.ray)).count();
                (
                    super::measure::Accuracy { mismatches, rays: rays.len(), ..Default::default() },
                    "any hit, towards a point light",
                )
            } else {
                let want: Vec<Option<Hit>> = rays.par_iter().map(|r| reference.intersect(r)).collect();
                let setting = if kind == "camera" {
                    "closest hit, 160x120 pinhole"
                } else {
                    "closest hit, aimed at kept surface points"
                };
                (accuracy(&ts, rays, &want), setting)
            };
            // The best of three rounds: this machine's speed drifts over seconds.
            let best = |threads: usize, closest: bool| -> anyhow::Result<f64> {
                let mut mr = 0.0f64;
                for _ in 0..3 {
                    let (m, _) = if closest {
                        throughput(threads, rays, min_s / 3.0, |r| ts.intersect(r).is_some())?
                    } else {
                        throughput(threads, &departures, min_s / 3.0, |d| ts.occluded_departing(d))?
                    };
                    mr = mr.max(m);
                }
                Ok(mr)
            };
            if kind == "shadow" {
                // The same rays asking for the closest hit: what the any-hit query saves.
                rep.rows.push(Row {
                    group: "rays".into(),
                    scene: name.clone(),
                    method: "freeform shadow, closest hit".into(),
                    setting: "the shadow rays, closest-hit query".into(),
                    threads: Some(1),
                    mrays_per_s: Some(best(1, true)?),
                    rays: Some(rays.len()),
                    ..Default::default()
                });
            }
            for threads in [1, all_threads] {
                let mr = best(threads, kind != "shadow")?;
                if threads == 1 && k < 2 {
                    ours[k] = mr;
                }
                rep.rows.push(Row {
                    group: "rays".into(),
                    scene: name.clone(),
                    method: format!("freeform {kind}"),
                    setting: setting.into(),
                    threads: Some(threads),
                    mrays_per_s: Some(mr),
                    build_s: Some(ts.stats.split_seconds + ts.stats.bvh_seconds),
                    memory_bytes: Some(ts.stats.memory_bytes),
                    primitives: Some(ts.patches.len()),
                    max_error: (kind != "shadow").then_some(acc.max_error),
                    rms_error: (kind != "shadow").then_some(acc.rms_error),
                    mismatches: Some(acc.mismatches),
                    rays: Some(rays.len()),
                    avg_newton_steps: (kind != "shadow").then_some(acc.avg_newton_steps),
                    fallback_share: (kind != "shadow").then_some(acc.fallback_share),
                });
                if threads == all_threads {
                    break; // one row when there is one thread
                }
            }
            let path = ray_dir.join(format!("{stem}-{kind}.txt"));
            write_rays(&path, rays)?;
            if kind == "shadow" {
                continue;
            }
            // The anchor traces the same file; our closest hits go beside it for comparison.
            let Some((python, script)) = &anchor else { continue };
            let hits_path = ray_dir.join(format!("{stem}-{kind}-freeform.txt"));
            std::fs::write(&hits_path, crate::trace_cmd::answer(&ts, rays, false, false))
                .with_context(|| format!("cannot write {}", hits_path.display()))?;
            match run_anchor(python, script, &file, &path, &hits_path) {
                Ok(a) => {
                    let diag = ts.bounds.diagonal();
                    let _ = writeln!(
                        ratios,
                        "| {name} | {kind} | {:.2} | {:.2} | {:.2} | {} |",
                        ours[k],
                        a.mrays,
                        ours[k] / a.mrays,
                        a.triangles
                    );
                    rep.rows.push(Row {
                        group: "rays".into(),
                        scene: name.clone(),
                        method: format!("embree {kind}"),
                        setting: "Embree 4 on OCC's mesh at 1e-5 of the diagonal (errors: from freeform's hits)".into(),
                        threads: Some(1),
                        mrays_per_s: Some(a.mrays),
                        memory_bytes: Some(a.mesh_bytes),
                        primitives: Some(a.triangles),
                        max_error: a.max_rel.map(|e| e * diag),
                        rms_error: a.rms_rel.map(|e| e * diag),
                        mismatches: a.disagree,
                        rays: Some(rays.len()),
                        ..Default::default()
                    });
                }
                Err(e) => eprintln!("rays/{name}: the anchor failed: {e:#}"),
            }
        }
    }
    let anchor_note = match &anchor {
        Some((p, s)) => format!("The anchor ran as `{} {}` on the same ray files.", p.display(), s.display()),
        None => "The anchor was not found (set FREEFORM_ANCHOR_PYTHON and FREEFORM_ANCHOR_SCRIPT, or set it up as \
                 ../shared/tools/embree_anchor.py's header says): no Embree rows."
            .into(),
    };
    let table = if ratios.is_empty() {
        String::new()
    } else {
        format!(
            "\n\nOne thread, closest hit:\n\n| model | rays | freeform Mrays/s | Embree Mrays/s | ratio | Embree triangles |\n|---|---|---:|---:|---:|---:|\n{ratios}"
        )
    };
    rep.section(
        "Rays: freeform against the tessellation route",
        &format!(
            "Every OCC model and shared IGES file, exact surfaces, default settings, without the model cache. \
             Camera rays: a {W}x{H} pinhole grid viewing the bounding box obliquely; random rays: from outside \
             the bounding sphere aimed at uniform points of kept surface; shadow rays: from the camera rays' hits \
             towards a point light (any hit; the row \"shadow, closest hit\" asks the same rays for the closest hit). Errors against the subdivision-only reference (shadow rays: \
             occlusion disagreements). {anchor_note}{table}"
        ),
    );
    rep.table(|r| r.group == "rays");
    Ok(())
}
