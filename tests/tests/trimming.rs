//! Trimmed patches, hard cases: the 400-hole plate, a loop of 500 segments, islands nested
//! three deep, points 1e-9 from a curve and exactly on segment endpoints, tangent loops,
//! reversed loops and broken real-file loops; every classification against the dense
//! winding-number reference, and rays through holes onto what lies behind.

use glam::{DVec2, DVec3};
use renderer::math::Ray;
use renderer::scene::Scene;
use renderer::trace_scene::{GeometrySettings, HitKind, TraceScene};
use renderer::trim::grid::{TrimGrid, TrimGridSettings};
use renderer::trim::prepared::TrimBuildSettings;
use renderer::trim::reference::Reference;
use renderer::trim::{TrimLoop, TrimSegment, TrimState, TrimSurface};
use workbench::bench::trimming::{cutout_trim, flower, hole_plate_scene, hole_plate_trim, plate_scene};

fn v(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

fn rng(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

/// Compares the grid with the reference on `n` random points over `[lo, hi]` and on points
/// at distances 1e-3 .. 1e-12 either side of random curve points. Asserts agreement for all
/// points farther than 1e-7 from a curve; returns the width of the band where they disagree
/// (the largest reference distance of a disagreeing point; 0 if none).
fn check_against_reference(surf: &TrimSurface, lo: DVec2, hi: DVec2, n: usize, samples: usize) -> f64 {
    let g = TrimGrid::build(surf, &TrimGridSettings::default());
    let r = Reference::new(surf, samples);
    let mut seed = 0x5eed ^ surf.segment_count() as u64;
    let mut pts: Vec<DVec2> = (0..n).map(|_| lo + (hi - lo) * v(rng(&mut seed), rng(&mut seed))).collect();
    let segs: Vec<TrimSegment> = surf.loops.iter().flat_map(|l| l.segments.iter().cloned()).collect();
    for k in 0..n / 4 {
        let s = &segs[k % segs.len()];
        let t = rng(&mut seed);
        let h = 1e-6;
        let d = s.eval((t + h).min(1.0)) - s.eval((t - h).max(0.0));
        let nrm = d.perp().normalize_or_zero();
        let dist = 10f64.powi(-3 - (k % 10) as i32);
        let sign = if k % 20 < 10 { 1.0 } else { -1.0 };
        pts.push(s.eval(t) + nrm * dist * sign);
    }
    let mut band = 0.0f64;
    for q in pts {
        let (want, dist) = r.classify(q, 0.0);
        let want = want.expect("min_dist 0 always decides");
        let got = g.contains(q);
        if got != want {
            assert!(dist <= 1e-7, "disagreement {dist:.3e} from a curve at {q} (grid {got}, reference {want})");
            band = band.max(dist);
        }
    }
    band
}

#[test]
fn plate_with_400_holes_matches_the_reference() {
    let surf = hole_plate_trim(2.0, 2.0, 20);
    assert_eq!(surf.loops.len(), 401);
    let band = check_against_reference(&surf, v(-0.05, -0.05), v(2.05, 2.05), 40_000, 10_000);
    eprintln!("400-hole plate: disagreement band {band:.3e}");
}

#[test]
fn loop_of_500_segments_matches_the_reference() {
    let surf = flower(500);
    assert_eq!(surf.segment_count(), 500);
    let band = check_against_reference(&surf, v(0.0, 0.0), v(1.0, 1.0), 40_000, 2_000);
    eprintln!("500-segment loop: disagreement band {band:.3e}");
}

fn nested() -> TrimSurface {
    // Outer, hole, island, hole, island, hole: islands three deep, mixed orientations.
    let c = v(0.5, 0.5);
    TrimSurface {
        loops: vec![
            TrimLoop::rect(v(0.0, 0.0), v(1.0, 1.0)),
            TrimLoop::circle(c, 0.45),
            TrimLoop::circle(c, 0.35).reversed(),
            TrimLoop::circle_arcs(c, 0.25, 7),
            TrimLoop::polygon(&[v(0.35, 0.35), v(0.65, 0.35), v(0.65, 0.65), v(0.35, 0.65)]),
            TrimLoop::circle(c, 0.1).reversed(),
            TrimLoop::circle(c, 0.05),
        ],
    }
}

#[test]
fn islands_nested_three_deep() {
    let surf = nested();
    let g = TrimGrid::build(&surf, &TrimGridSettings::default());
    // Along the diagonal from the corner: kept, cut, kept, cut, kept, cut, kept.
    let expect = [(0.03, true), (0.1, false), (0.18, true), (0.28, false), (0.37, true), (0.43, false), (0.49, true)];
    for (d, kept) in expect {
        assert_eq!(g.contains(v(0.5 - (0.5 - d), 0.5)), kept, "at x = {d}");
    }
    let band = check_against_reference(&surf, v(-0.1, -0.1), v(1.1, 1.1), 40_000, 5_000);
    eprintln!("nested islands: disagreement band {band:.3e}");
}

#[test]
fn points_near_and_on_curves() {
    let surf = hole_plate_trim(1.0, 1.0, 3);
    let g = TrimGrid::build(&surf, &TrimGridSettings::default());
    for l in &surf.loops {
        for s in &l.segments {
            // Exactly on the endpoints and on the curve: kept (closed trim regions).
            assert!(g.contains(s.start()) && g.contains(s.end()) && g.contains(s.eval(0.37)));
            // 1e-9 either side along the normal at a few points, endpoints included.
            for t in [0.0, 0.25, 0.5, 1.0] {
                let d = s.eval((t + 1e-6f64).min(1.0)) - s.eval((t - 1e-6f64).max(0.0));
                let n = d.perp().normalize();
                let p = s.eval(t);
                let (a, b) = (p + n * 1e-9, p - n * 1e-9);
                let side = g.contains(p + n * 1e-4);
                assert_eq!(g.contains(a), side, "1e-9 on the side of {} at t = {t}", p + n * 1e-4);
                assert_eq!(g.contains(b), !side, "1e-9 on the other side at t = {t}");
            }
        }
    }
}

#[test]
fn tangent_loops() {
    // Two holes touching each other, one touching the outer boundary from inside, and a hole
    // touching an island.
    let surf = TrimSurface {
        loops: vec![
            TrimLoop::rect(v(0.0, 0.0), v(1.0, 1.0)),
            TrimLoop::circle(v(0.25, 0.25), 0.15),
            TrimLoop::circle(v(0.55, 0.25), 0.15),
            TrimLoop::circle(v(0.85, 0.75), 0.15),
            TrimLoop::circle(v(0.3, 0.7), 0.2),
            TrimLoop::circle(v(0.3, 0.6), 0.1),
        ],
    };
    let g = TrimGrid::build(&surf, &TrimGridSettings::default());
    for p in [v(0.4, 0.25), v(1.0, 0.75), v(0.3, 0.5)] {
        assert!(g.contains(p), "tangent point {p} is on curves: kept");
    }
    let band = check_against_reference(&surf, v(-0.05, -0.05), v(1.05, 1.05), 40_000, 5_000);
    eprintln!("tangent loops: disagreement band {band:.3e}");
}

#[test]
fn reversed_loops_classify_the_same() {
    let a = nested();
    let b = TrimSurface { loops: a.loops.iter().map(|l| l.reversed()).collect() };
    let (ga, gb) = (TrimGrid::build(&a, &Default::default()), TrimGrid::build(&b, &Default::default()));
    let mut seed = 3;
    for _ in 0..50_000 {
        let q = v(rng(&mut seed) * 1.2 - 0.1, rng(&mut seed) * 1.2 - 0.1);
        assert_eq!(ga.contains(q), gb.contains(q), "at {q}");
    }
}

#[test]
fn broken_real_file_loops_neither_panic_nor_leak() {
    let mut outer = TrimLoop::rect(v(-1e-6, -1e-6), v(1.0 + 1e-6, 1.0 + 1e-6)); // slightly outside the domain
    outer.segments[1].p[0] += v(0.0, 2e-4); // a gap
    outer.segments.insert(2, TrimSegment::line(outer.segments[1].end(), outer.segments[1].end())); // zero length
    let mut dup = TrimLoop::circle(v(0.3, 0.3), 0.1);
    dup.segments[0].p[1] = dup.segments[0].p[0]; // duplicate control points
    // A self-touching figure eight (two lobes meeting at (0.7, 0.7)).
    let eight = TrimLoop::polygon(&[v(0.7, 0.7), v(0.8, 0.6), v(0.9, 0.7), v(0.7, 0.7), v(0.6, 0.8), v(0.7, 0.9)]);
    let on_edge = TrimLoop::polygon(&[v(0.4, 0.0), v(0.6, 0.0), v(0.5, 0.15)]); // on the domain edge
    let nan = TrimLoop { segments: vec![TrimSegment::line(v(f64::NAN, 0.0), v(0.5, 0.5))] };
    let surf = TrimSurface { loops: vec![outer, dup, eight, on_edge, nan] };
    let g = TrimGrid::build(&surf, &TrimGridSettings::default());
    assert!(!g.warnings.is_empty());
    let joined = g.warnings.join("\n");
    assert!(joined.contains("gap") && joined.contains("zero-length"), "{joined}");
    // Compare against the reference of the repaired loops (the gap bridged by a line).
    let (fixed, _) = renderer::trim::repair::repair(&surf);
    let band = check_against_reference(&fixed, v(-0.1, -0.1), v(1.1, 1.1), 20_000, 2_000);
    eprintln!("broken loops: disagreement band {band:.3e}");
    assert!(g.contains(v(0.05, 0.5)) && !g.contains(v(0.3, 0.3)) && !g.contains(v(0.5, 0.05)));
}

/// A scene of the 400-hole plate and, `gap` below it, an untrimmed copy.
fn two_plates(gap: f64) -> Scene {
    let mut s = hole_plate_scene(20, true);
    let mut below = plate_scene(2, 2, None);
    for p in below.geometry_mut().patches.iter_mut() {
        p.patch = p.patch.map_points(|c| c - glam::DVec3::Y * gap);
    }
    s.append(below);
    s
}

#[test]
fn rays_through_holes_reach_what_is_behind() {
    let scene = two_plates(0.5);
    scene.validate().expect("valid");
    let ts = TraceScene::build(&scene, &GeometrySettings::default());
    let plate = TraceScene::build(&plate_scene(2, 2, None), &GeometrySettings::default());
    let (mut through, mut kept) = (0, 0);
    for j in 0..20 {
        for i in 0..20 {
            let c = DVec3::new(0.05 + 0.1 * i as f64, 0.0, 0.05 + 0.1 * j as f64);
            // Straight down through each hole's centre: the front plate is cut away there.
            let ray = Ray::new(c + DVec3::Y * 3.0, -DVec3::Y);
            let h = ts.intersect(&ray).expect("the plate below is hit");
            let HitKind::Patch { patch, u, v, .. } = h.kind else { panic!("patches only") };
            assert!(patch >= 4, "hole ({i}, {j}) let a trimmed hit through");
            assert_eq!(ts.trims.state(patch as usize, u, v), TrimState::Untrimmed);
            through += 1;
            let all = ts.intersect_all_classified(&ray);
            assert_eq!(all.iter().filter(|h| h.1 == TrimState::Trimmed).count(), 1, "{all:?}");
            assert_eq!(ts.intersect_all(&ray).len(), 1);
            // Between holes: the front plate, at exactly the untrimmed plate's point.
            let ray = Ray::new(c + DVec3::new(0.045, 3.0, 0.045), -DVec3::Y);
            let h = ts.intersect(&ray).expect("front plate");
            let p = plate.intersect(&ray).expect("untrimmed plate");
            assert!((h.point - p.point).length() < 1e-12);
            assert_eq!(ts.trim_state(&h), TrimState::Kept);
            kept += 1;
            // Shadow rays agree.
            assert!(ts.occluded(&Ray::new(c + DVec3::Y * 3.0, -DVec3::Y)));
        }
    }
    assert_eq!((through, kept), (400, 400));
    // Grazing rays across the plate see only kept hits.
    for k in 0..200 {
        let z = 0.013 + k as f64 * 0.0099;
        let ray = Ray::new(DVec3::new(-1.0, 0.4, z), DVec3::new(1.0, -0.25, 0.013));
        for h in ts.intersect_all(&ray) {
            assert_ne!(ts.trim_state(&h), TrimState::Trimmed);
        }
    }
}

#[test]
fn culling_and_shrinking_change_no_hit() {
    let scene = plate_scene(4, 4, Some(cutout_trim()));
    let settings = GeometrySettings::default();
    let full = TraceScene::build_with_trims(
        &scene,
        &settings,
        &TrimBuildSettings { cull: false, shrink_depth: 0, ..Default::default() },
    );
    let culled = TraceScene::build(&scene, &settings);
    let st = culled.trims.stats;
    assert_eq!(st.culled_patches, 4, "{st:?}");
    assert!(st.culled_subpatches >= 4 && st.shrunk_subpatches > 0, "{st:?}");
    assert!(st.box_area_after < st.box_area_before);
    let mut seed = 9;
    let mut hits = 0;
    for _ in 0..20_000 {
        let o = DVec3::new(rng(&mut seed) * 4.4 - 0.2, 2.0, rng(&mut seed) * 4.4 - 0.2);
        let d = DVec3::new(rng(&mut seed) - 0.5, -2.0, rng(&mut seed) - 0.5);
        let ray = Ray::new(o, d);
        let (a, b) = (full.intersect(&ray), culled.intersect(&ray));
        match (a, b) {
            (Some(a), Some(b)) => assert!((a.point - b.point).length() < 1e-9, "{a:?} {b:?}"),
            (None, None) => {}
            _ => panic!("culling changed a hit: {a:?} {b:?} on {ray:?}"),
        }
        hits += a.is_some() as usize;
    }
    assert!(hits > 3_000, "{hits}");
}

#[test]
fn scene_file_trims_and_trace_reports_them() {
    let dir = std::env::temp_dir().join(format!("trim-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let patch: Vec<String> =
        (0..16).map(|k| format!("[{}, 0, {}]", (k % 4) as f64 / 3.0, (k / 4) as f64 / 3.0)).collect();
    let text = format!(
        "[[object]]\npatches = [[{}]]\n[object.trim]\nloops = [[ [[0,0],[1,0]], [[1,0],[1,1]], [[1,1],[0,1]], [[0,1],[0,0.5],[0,0]] ]]\ncircles = [[0.5, 0.5, 0.25]]\npolygons = [[[0.05,0.05],[0.15,0.05],[0.1,0.15]]]\n",
        patch.join(", ")
    );
    let path = dir.join("plate.toml");
    std::fs::write(&path, &text).expect("write");
    let loaded = import::load(&path);
    let _ = std::fs::remove_dir_all(&dir);
    let loaded = loaded.expect("scene loads");
    assert_eq!(loaded.scene.trim_surfaces.len(), 1);
    assert_eq!(loaded.scene.trim_surfaces[0].loops.len(), 3);
    assert_eq!(loaded.scene.patch_trims.len(), 1);
    let ts = TraceScene::build(&loaded.scene, &GeometrySettings::default());
    let rays = [
        Ray::new(DVec3::new(0.5, 1.0, 0.5), -DVec3::Y), // through the circular hole
        Ray::new(DVec3::new(0.1, 1.0, 0.9), -DVec3::Y), // kept
        Ray::new(DVec3::new(0.1, 1.0, 0.08), -DVec3::Y), // through the triangle hole
    ];
    let out = workbench::trace_cmd::answer(&ts, &rays, true, true);
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines[0].ends_with("trimmed"), "{out}");
    assert!(lines[1].ends_with("kept"), "{out}");
    assert!(lines[2].ends_with("trimmed"), "{out}");
    let closest = workbench::trace_cmd::answer(&ts, &rays, false, true);
    let lines: Vec<&str> = closest.lines().collect();
    assert_eq!(lines[0], "miss");
    assert!(lines[1].ends_with("kept"), "{closest}");
}

#[test]
fn surfaces_sharing_a_trim_edge_leave_no_crack() {
    // One plate patch twice: surface 0 keeps the left of a wavy cubic edge, surface 1 the
    // right; every ray across the edge hits one of them.
    let edge = TrimSegment::cubic(v(0.5, 0.0), v(0.3, 0.35), v(0.7, 0.65), v(0.5, 1.0));
    let back = TrimSegment::cubic(edge.p[3], edge.p[2], edge.p[1], edge.p[0]);
    let left = TrimLoop {
        segments: vec![
            TrimSegment::line(v(0.0, 0.0), v(0.5, 0.0)),
            edge.clone(),
            TrimSegment::line(v(0.5, 1.0), v(0.0, 1.0)),
            TrimSegment::line(v(0.0, 1.0), v(0.0, 0.0)),
        ],
    };
    let right = TrimLoop {
        segments: vec![
            TrimSegment::line(v(0.5, 0.0), v(1.0, 0.0)),
            TrimSegment::line(v(1.0, 0.0), v(1.0, 1.0)),
            TrimSegment::line(v(1.0, 1.0), v(0.5, 1.0)),
            back,
        ],
    };
    let mut scene = plate_scene(1, 1, Some(TrimSurface { loops: vec![left] }));
    let mut other = plate_scene(1, 1, Some(TrimSurface { loops: vec![right] }));
    other.geometry_mut().patch_trims[0].surface = 0;
    scene.append(other);
    scene.validate().expect("valid");
    let ts = TraceScene::build(&scene, &GeometrySettings::default());
    let mut seed = 21;
    for k in 0..20_000 {
        // Points on the edge and within 1e-12 .. 1e-6 of it.
        // Away from the patch's own edges, which slanted rays would leave.
        let t = 0.02 + 0.96 * rng(&mut seed);
        let p = edge.eval(t) + v(10f64.powi(-6 - k % 7) * if k % 2 == 0 { 1.0 } else { -1.0 }, 0.0);
        let p = if k % 10 == 0 { edge.eval(t) } else { p };
        let ray = Ray::new(DVec3::new(p.x, 1.0, p.y), DVec3::new(1e-3, -1.0, 2e-3));
        let hits = ts.intersect_all(&ray);
        assert!(!hits.is_empty(), "crack at {p}");
        assert_eq!(hits.len(), 1, "double hit at {p}: {hits:?}");
    }
}

#[test]
fn a_trim_surface_with_a_nan_point_is_named_by_its_index() {
    let mut scene = plate_scene(1, 1, Some(TrimSurface { loops: vec![TrimLoop::circle(DVec2::splat(0.5), 0.3)] }));
    scene.validate().expect("valid");
    scene
        .geometry_mut()
        .trim_surfaces
        .push(TrimSurface { loops: vec![TrimLoop::circle(DVec2::new(f64::NAN, 0.5), 0.3)] });
    let e = scene.validate().expect_err("a NaN point");
    assert_eq!(e, renderer::scene::SceneError::BadTrimSurface { index: 1 });
    assert_eq!(e.to_string(), "trim surface 1 has a NaN or infinite point or a segment of bad degree");
}
