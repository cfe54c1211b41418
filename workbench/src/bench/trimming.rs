//! The `trimming` group: trim classification time per query against segments and loops per
//! surface (grid against a scan of every piece, each beside its disagreement with the dense
//! winding-number reference), render throughput of the 400-hole plate trimmed against
//! untrimmed, the cost of a trimmed hit, and the culling and bound-shrinking statistics.
//!
//! The shapes are public so the integration tests trace the same plate.

use std::time::Instant;

use rayon::prelude::*;
use renderer::camera::Camera;
use renderer::geometry::bezier_patch::BezierPatch;
use renderer::glam::{DVec2, DVec3};
use renderer::math::Ray;
use renderer::sampling::mix64;
use renderer::scene::{Scene, ScenePatch, SceneTriangle};
use renderer::trace_scene::{GeometrySettings, Hit, HitKind, TraceScene};
use renderer::trim::grid::{TrimGrid, TrimGridSettings};
use renderer::trim::prepared::TrimBuildSettings;
use renderer::trim::reference::Reference;
use renderer::trim::{PatchTrim, TrimLoop, TrimState, TrimSurface};

use super::measure::{accuracy, primary_rays, throughput};
use super::report::{Report, Row};

/// The plate's height over `(s, t)`: a gentle bump, so the patches are truly bicubic.
fn height(s: f64, t: f64) -> f64 {
    0.12 * (2.6 * s).sin() * (2.3 * t).cos()
}

/// `nu x nv` bicubic patches over `[0, nu] x [0, nv]` (x = s, z = t, y up), patch `k` covering
/// `[k % nu, k % nu + 1] x [k / nu, k / nu + 1]` with `u` along s and `v` along t. Shared
/// edges have identical control points.
pub fn plate_patches(nu: usize, nv: usize) -> Vec<BezierPatch> {
    let mut out = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let mut cp = [DVec3::ZERO; 16];
            for b in 0..4 {
                for a in 0..4 {
                    let (s, t) = (i as f64 + a as f64 / 3.0, j as f64 + b as f64 / 3.0);
                    cp[4 * b + a] = DVec3::new(s, height(s, t), t);
                }
            }
            out.push(BezierPatch::new(cp));
        }
    }
    out
}

/// The outer boundary `[0, w] x [0, h]` (exactly on the domain boundary) and `k x k` circular
/// holes of four cubic arcs each, on a regular grid.
pub fn hole_plate_trim(w: f64, h: f64, k: usize) -> TrimSurface {
    let mut loops = vec![TrimLoop::rect(DVec2::ZERO, DVec2::new(w, h))];
    let (px, py) = (w / k as f64, h / k as f64);
    let r = 0.35 * px.min(py);
    for j in 0..k {
        for i in 0..k {
            loops.push(TrimLoop::circle(DVec2::new((i as f64 + 0.5) * px, (j as f64 + 0.5) * py), r));
        }
    }
    TrimSurface { loops }
}

/// A scene of 2 x 2 plate patches sharing one trimmed surface with `k x k` holes (`k = 20`:
/// the 400-hole plate); `trimmed = false` leaves the same patches untrimmed.
pub fn hole_plate_scene(k: usize, trimmed: bool) -> Scene {
    plate_scene(2, 2, trimmed.then(|| hole_plate_trim(2.0, 2.0, k)))
}

/// `nu x nv` plate patches, all sharing `trim` (if any) over `[0, nu] x [0, nv]`.
pub fn plate_scene(nu: usize, nv: usize, trim: Option<TrimSurface>) -> Scene {
    let patches = plate_patches(nu, nv);
    let mut scene = Scene::from(renderer::scene::Geometry {
        patches: patches.iter().map(|&patch| ScenePatch { patch: patch.into(), material: 0 }).collect(),
        ..Default::default()
    });
    if let Some(trim) = trim {
        scene.geometry_mut().trim_surfaces.push(trim);
        scene.geometry_mut().patch_trims = (0..nu * nv)
            .map(|p| {
                let (i, j) = ((p % nu) as f64, (p / nu) as f64);
                PatchTrim { patch: p as u32, surface: 0, s: [i, i + 1.0], t: [j, j + 1.0], angular: [false; 2] }
            })
            .collect();
    }
    scene
}

/// A 4 x 4-patch plate cut to a disc of radius 1.3 with a square window: the four corner
/// patches lie wholly outside the trim, many sub-patches partly.
pub fn cutout_trim() -> TrimSurface {
    TrimSurface {
        loops: vec![
            TrimLoop::circle(DVec2::splat(2.0), 1.3),
            TrimLoop::rect(DVec2::splat(1.6), DVec2::splat(2.4)).reversed(),
        ],
    }
}

/// A ground square under the plate, seen through the holes.
pub fn ground(scene: &mut Scene) {
    let y = -0.4;
    let (a, b, c, d) =
        (DVec3::new(-2.0, y, -2.0), DVec3::new(4.0, y, -2.0), DVec3::new(4.0, y, 4.0), DVec3::new(-2.0, y, 4.0));
    for tri in [[a, c, b], [a, d, c]] {
        let tri = renderer::geometry::triangle::Triangle { v: tri };
        scene.geometry_mut().triangles.push(SceneTriangle { tri, normals: None, uv: None, material: 0 });
    }
}

/// Looking down on the plate at an angle; most primary rays hit it.
pub fn plate_camera() -> Camera {
    Camera::look_at(DVec3::new(1.0, 2.1, -0.9), DVec3::new(1.0, 0.0, 0.95), DVec3::Y, 42.0)
}

/// A single loop of `n` cubic arcs on a wavy circle (a flower), for the segment sweep.
pub fn flower(n: usize) -> TrimSurface {
    let mut l = TrimLoop::circle_arcs(DVec2::splat(0.5), 0.4, n);
    // Move every other joint in and out: the loop stays closed and non-convex.
    let m = l.segments.len();
    if m >= 4 {
        for k in (0..m).step_by(2) {
            let nk = (k + m - 1) % m;
            let c = DVec2::splat(0.5);
            let p = l.segments[k].p[0];
            let q = c + (p - c) * 0.85;
            let d = q - p;
            l.segments[k].p[0] = q;
            l.segments[k].p[1] += d;
            l.segments[nk].p[3] = q;
            l.segments[nk].p[2] += d;
        }
    }
    TrimSurface { loops: vec![l] }
}

/// Crossing parity over every piece (no grid): the baseline the grid is measured against.
fn scan_contains(g: &TrimGrid, q: DVec2) -> bool {
    let mut inside = false;
    for p in &g.pieces {
        if p.lo.y <= q.y && q.y < p.hi.y && p.lo.x < q.x && (p.hi.x < q.x || p.x_at_y(q.y) < q.x) {
            inside = !inside;
        }
    }
    inside
}

fn lcg(seed: &mut u64) -> f64 {
    *seed = mix64(*seed);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

/// Classification speed (ns per query, one thread) and disagreements with the reference.
fn classification_rows(rep: &mut Report, quick: bool) {
    let queries = if quick { 20_000 } else { 200_000 };
    let checked = if quick { 500 } else { 4_000 };
    let seg_sweep: &[usize] = if quick { &[4, 64, 1000] } else { &[4, 16, 64, 250, 1000] };
    let loop_sweep: &[usize] = if quick { &[1, 10, 20] } else { &[1, 2, 4, 10, 20] };
    let mut cases: Vec<(String, String, TrimSurface)> = Vec::new();
    for &n in seg_sweep {
        cases.push(("flower".into(), format!("1 loop, {n} segments"), flower(n)));
    }
    for &k in loop_sweep {
        let s = hole_plate_trim(1.0, 1.0, k);
        let label = format!("{} loops, {} segments", s.loops.len(), s.segment_count());
        cases.push(("hole plate".into(), label, s));
    }
    for (scene, label, surf) in &cases {
        let t0 = Instant::now();
        let g = TrimGrid::build(surf, &TrimGridSettings::default());
        let build = t0.elapsed().as_secs_f64();
        let mut seed = 11;
        let pts: Vec<DVec2> =
            (0..queries).map(|_| DVec2::new(lcg(&mut seed) * 1.1 - 0.05, lcg(&mut seed) * 1.1 - 0.05)).collect();
        let reference = Reference::new(surf, 1000);
        let time = |f: &dyn Fn(DVec2) -> bool| {
            let t0 = Instant::now();
            let mut n = 0usize;
            let mut reps = 0;
            while reps == 0 || t0.elapsed().as_secs_f64() < if quick { 0.05 } else { 0.3 } {
                n += pts.iter().filter(|&&q| f(q)).count();
                reps += 1;
            }
            std::hint::black_box(n);
            t0.elapsed().as_secs_f64() / (reps * pts.len()) as f64 * 1e9
        };
        let grid_ns = time(&|q| g.contains(q));
        let scan_ns = time(&|q| scan_contains(&g, q));
        let (mut wrong_grid, mut wrong_scan, mut n) = (0, 0, 0);
        for q in pts.iter().take(checked) {
            if let (Some(r), _) = reference.classify(*q, 1e-7) {
                n += 1;
                wrong_grid += (g.contains(*q) != r) as usize;
                wrong_scan += (scan_contains(&g, *q) != r) as usize;
            }
        }
        let (nx, ny) = g.cells();
        for (method, ns, wrong) in [("grid", grid_ns, wrong_grid), ("scan all pieces", scan_ns, wrong_scan)] {
            rep.rows.push(Row {
                group: "trimming".into(),
                scene: scene.clone(),
                method: format!("classify: {method}"),
                setting: format!(
                    "{label}; {} pieces; grid {nx}x{ny}, {:.1}/cell",
                    g.pieces.len(),
                    g.avg_items_per_cell()
                ),
                threads: Some(1),
                // Millions of classifications per second.
                mrays_per_s: Some(1e3 / ns),
                build_s: Some(build),
                memory_bytes: Some(g.memory_bytes()),
                primitives: Some(g.pieces.len()),
                mismatches: Some(wrong),
                rays: Some(n),
                ..Default::default()
            });
        }
    }
}

/// Trace statistics of `ts` over `rays`: kept and trimmed-away sub-patch hits.
fn hit_shares(ts: &TraceScene, rays: &[Ray]) -> (usize, usize) {
    rays.par_iter()
        .map(|r| {
            let hits = ts.intersect_all_classified(r);
            let kept = hits.iter().filter(|h| h.1 == TrimState::Kept).count();
            let trimmed = hits.iter().filter(|h| h.1 == TrimState::Trimmed).count();
            (kept, trimmed)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// Render throughput of the hole plate, trimmed (culling and shrinking on and off) against
/// untrimmed, and the cost of a trimmed hit.
fn render_rows(rep: &mut Report, quick: bool) -> anyhow::Result<String> {
    let (w, h) = if quick { (240, 180) } else { (640, 480) };
    let min_s = if quick { 0.1 } else { 0.5 };
    let cam = plate_camera();
    let rays = primary_rays(&cam, w, h);
    let plain = TraceScene::build(&hole_plate_scene(20, false), &GeometrySettings::default());
    let scene = hole_plate_scene(20, true);
    let configs = [
        ("cull + shrink", TrimBuildSettings::default()),
        ("cull only", TrimBuildSettings { shrink_depth: 0, ..Default::default() }),
        ("no cull, no shrink", TrimBuildSettings { cull: false, shrink_depth: 0, ..Default::default() }),
    ];
    // Reference for the trimmed scene: the robust intersector, same trims.
    let reference = {
        let s = GeometrySettings {
            intersect: renderer::intersect::IntersectSettings {
                newton_tolerance: 1e-13,
                robust_only: true,
                ..Default::default()
            },
            ..Default::default()
        };
        TraceScene::build(&scene, &s)
    };
    let ref_rays: Vec<Ray> = rays.iter().step_by(if quick { 7 } else { 13 }).copied().collect();
    let refs: Vec<_> = ref_rays.par_iter().map(|r| reference.intersect(r)).collect();
    let (pu, _) = throughput(2, &rays, min_s, |r| plain.intersect(r).is_some())?;
    rep.rows.push(Row {
        group: "trimming".into(),
        scene: "400-hole plate".into(),
        method: "primary rays".into(),
        setting: "untrimmed".into(),
        threads: Some(2),
        mrays_per_s: Some(pu),
        build_s: None,
        primitives: Some(plain.stats.subpatches),
        rays: Some(rays.len()),
        ..Default::default()
    });
    let mut text = String::new();
    let mut kept_rays: Vec<Ray> = Vec::new();
    for (label, tb) in &configs {
        let t0 = Instant::now();
        let ts = TraceScene::build_with_trims(&scene, &GeometrySettings::default(), tb);
        let build = t0.elapsed().as_secs_f64();
        let (mr, hits) = throughput(2, &rays, min_s, |r| ts.intersect(r).is_some())?;
        let acc = accuracy(&ts, &ref_rays, &refs);
        let (kept, trimmed) = hit_shares(&ts, &rays);
        let st = ts.trims.stats;
        rep.rows.push(Row {
            group: "trimming".into(),
            scene: "400-hole plate".into(),
            method: "primary rays".into(),
            setting: format!("trimmed, {label}"),
            threads: Some(2),
            mrays_per_s: Some(mr),
            build_s: Some(build),
            memory_bytes: Some(st.memory_bytes),
            primitives: Some(ts.stats.subpatches),
            max_error: Some(acc.max_error),
            rms_error: Some(acc.rms_error),
            mismatches: Some(acc.mismatches),
            rays: Some(acc.rays),
            ..Default::default()
        });
        text.push_str(&format!(
            "- {label}: {} trimmed patches, {} sub-patches of them, {} culled ({} whole patches culled), {} \
             bounds shrunk (box area {:.3} -> {:.3}); of the sub-patch hits along all {} primary rays, {} kept \
             and {} trimmed away ({:.1}%); {} rays hit; trim build {:.4} s.\n",
            st.trimmed_patches,
            st.trimmed_subpatches,
            st.culled_subpatches,
            st.culled_patches,
            st.shrunk_subpatches,
            st.box_area_before,
            st.box_area_after,
            rays.len(),
            kept,
            trimmed,
            100.0 * trimmed as f64 / (kept + trimmed).max(1) as f64,
            hits,
            st.build_seconds
        ));
        if kept_rays.is_empty() {
            kept_rays = rays
                .iter()
                .filter(|r| matches!(ts.intersect(r).map(|h| h.kind), Some(HitKind::Patch { .. })))
                .copied()
                .collect();
            // Cost of a hit: the same rays (each hits the kept plate), trimmed against untrimmed.
            // Alternated three times, best of each: the machine is shared and noisy.
            let (mut tk, mut uk) = (0.0f64, 0.0f64);
            for _ in 0..3 {
                tk = tk.max(throughput(1, &kept_rays, min_s, |r| ts.intersect(r).is_some())?.0);
                uk = uk.max(throughput(1, &kept_rays, min_s, |r| plain.intersect(r).is_some())?.0);
            }
            for (setting, v) in [("untrimmed", uk), ("trimmed, cull + shrink", tk)] {
                rep.rows.push(Row {
                    group: "trimming".into(),
                    scene: "400-hole plate".into(),
                    method: "rays hitting the kept plate".into(),
                    setting: setting.into(),
                    threads: Some(1),
                    mrays_per_s: Some(v),
                    rays: Some(kept_rays.len()),
                    ..Default::default()
                });
            }
            text.push_str(&format!(
                "- A trimmed hit costs {:+.1}% against an untrimmed one (target: at most +25%): {} rays that hit \
                 the kept plate, one thread, {:.3} vs {:.3} Mrays/s.\n",
                100.0 * (uk / tk - 1.0),
                kept_rays.len(),
                tk,
                uk
            ));
        }
    }
    Ok(text)
}

/// The cut-out plate (a disc with a square window over 4 x 4 patches): culling and
/// bound-shrinking statistics and their effect on throughput.
fn cutout_rows(rep: &mut Report, quick: bool) -> anyhow::Result<String> {
    let (w, h) = if quick { (240, 180) } else { (640, 480) };
    let min_s = if quick { 0.1 } else { 0.5 };
    let scene = plate_scene(4, 4, Some(cutout_trim()));
    let cam = Camera::look_at(DVec3::new(2.0, 4.0, -1.5), DVec3::new(2.0, 0.0, 2.0), DVec3::Y, 50.0);
    let rays = primary_rays(&cam, w, h);
    let mut text = String::new();
    let configs = [
        ("no cull, no shrink", TrimBuildSettings { cull: false, shrink_depth: 0, ..Default::default() }),
        ("cull + shrink", TrimBuildSettings::default()),
    ];
    // Errors of each configuration against the first (nothing culled or shrunk).
    let mut reference: Vec<Option<Hit>> = Vec::new();
    for (label, tb) in &configs {
        let ts = TraceScene::build_with_trims(&scene, &GeometrySettings::default(), tb);
        let (mr, _) = throughput(2, &rays, min_s, |r| ts.intersect(r).is_some())?;
        if reference.is_empty() {
            reference = rays.par_iter().map(|r| ts.intersect(r)).collect();
        }
        let acc = accuracy(&ts, &rays, &reference);
        let (kept, trimmed) = hit_shares(&ts, &rays);
        let st = ts.trims.stats;
        rep.rows.push(Row {
            group: "trimming".into(),
            scene: "cut-out plate".into(),
            method: "primary rays".into(),
            setting: format!("trimmed, {label}"),
            threads: Some(2),
            mrays_per_s: Some(mr),
            primitives: Some(ts.stats.subpatches),
            max_error: Some(acc.max_error),
            mismatches: Some(acc.mismatches),
            rays: Some(acc.rays),
            ..Default::default()
        });
        text.push_str(&format!(
            "- cut-out plate, {label}: {} of {} sub-patches culled ({} of {} patches wholly), {} bounds shrunk (box area {:.3} -> {:.3}); sub-patch hits: {kept} kept, {trimmed} trimmed away ({:.1}%).\n",
            st.culled_subpatches,
            st.trimmed_subpatches,
            st.culled_patches,
            st.trimmed_patches,
            st.shrunk_subpatches,
            st.box_area_before,
            st.box_area_after,
            100.0 * trimmed as f64 / (kept + trimmed).max(1) as f64,
        ));
    }
    Ok(text)
}

pub fn run(rep: &mut Report, quick: bool) -> anyhow::Result<()> {
    eprintln!("trimming: classification sweeps");
    classification_rows(rep, quick);
    rep.section(
        "Trimming: classification",
        "Time per point classification (one thread; `Mrays/s` = millions of classifications per second) on \
         random points over the trim's box, for the grid and for a scan of every monotone piece; mismatches \
         against the dense winding-number reference (1000 samples per segment) on points farther than 1e-7 from \
         a curve. The flower is one wavy loop of N cubic arcs; the hole plate is an outer square with k x k \
         circular holes of four cubic arcs each.",
    );
    rep.table(|r| r.group == "trimming" && r.method.starts_with("classify"));
    eprintln!("trimming: render throughput");
    let mut text = render_rows(rep, quick)?;
    text.push_str(&cutout_rows(rep, quick)?);
    rep.section(
        "Trimming: the 400-hole plate",
        &format!(
            "2 x 2 bicubic patches sharing one trimmed surface (outer square on the domain boundary, 20 x 20 \
             circular holes). Primary rays (closest hit, no shading), 2 threads; errors against the robust \
             intersector with the same trims.\n\n{text}"
        ),
    );
    rep.table(|r| r.group == "trimming" && !r.method.starts_with("classify"));
    Ok(())
}
