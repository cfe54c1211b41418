//! Closed surfaces: rays from inside always hit, rays from outside cross an even number of
//! times, shared edges and corners are hit exactly once, and a millimetre model far from the
//! origin keeps its relative accuracy.

use freeform_tests::{Rng, blob, flat_grid, trace_scene};
use glam::DVec3;
use rayon::prelude::*;
use renderer::math::Ray;
use renderer::trace_scene::{GeometrySettings, TraceScene};

#[test]
fn a_million_rays_from_inside_all_hit() {
    let ts = trace_scene(&blob());
    let misses: Vec<usize> = (0..1_000_000usize)
        .into_par_iter()
        .filter(|&k| {
            let mut rng = Rng(k as u64 * 7919 + 1);
            let o = rng.direction() * rng.range(0.0, 0.3);
            ts.intersect(&Ray::new(o, rng.direction())).is_none()
        })
        .collect();
    assert!(misses.is_empty(), "{} holes, first at ray {}", misses.len(), misses[0]);
}

#[test]
fn rays_from_outside_cross_an_even_number_of_times() {
    let ts = trace_scene(&blob());
    let odd: Vec<(usize, usize)> = (0..100_000usize)
        .into_par_iter()
        .filter_map(|k| {
            let mut rng = Rng(k as u64 * 104_729 + 3);
            let o = rng.direction() * 3.0;
            let target = DVec3::new(rng.range(-1.1, 1.1), rng.range(-1.1, 1.1), rng.range(-1.1, 1.1));
            let n = ts.intersect_all(&Ray::new(o, target - o)).len();
            (n % 2 == 1).then_some((k, n))
        })
        .collect();
    assert!(odd.is_empty(), "{} rays with an odd hit count, e.g. {:?}", odd.len(), &odd[..odd.len().min(5)]);
}

#[test]
fn shared_edges_and_corners_are_hit_exactly_once() {
    let patches = blob();
    let ts = trace_scene(&patches);
    // Points on every boundary curve of every face, and the eight cube corners.
    let mut targets = Vec::new();
    for p in &patches {
        for k in 0..=200 {
            let s = k as f64 / 200.0;
            targets.extend([p.eval(s, 0.0), p.eval(s, 1.0), p.eval(0.0, s), p.eval(1.0, s)]);
        }
    }
    for (i, target) in targets.iter().enumerate() {
        let from_inside = ts.intersect_all(&Ray::new(DVec3::new(0.01, -0.02, 0.015), *target));
        assert_eq!(from_inside.len(), 1, "ray {i} from inside through {target}: {from_inside:?}");
        let o = *target * 3.0 + DVec3::new(1e-3, 2e-3, -1e-3);
        let through = ts.intersect_all(&Ray::new(o, DVec3::new(0.01, 0.0, -0.02) - o));
        assert_eq!(through.len(), 2, "ray {i} from outside through {target}: {through:?}");
    }
}

#[test]
fn shared_edges_of_a_flat_grid_are_hit_exactly_once() {
    let ts = trace_scene(&flat_grid(4));
    for a in 0..=40 {
        for b in 0..=40 {
            // Lines x = integer, y = integer and their crossings (shared corners of 4 patches).
            let (x, y) = (a as f64 * 0.1, b as f64 * 0.1);
            if (x.fract() != 0.0 && y.fract() != 0.0) || x <= 0.0 || y <= 0.0 || x >= 4.0 || y >= 4.0 {
                continue;
            }
            for d in [DVec3::new(0.0, 0.0, -1.0), DVec3::new(0.3, -0.2, -1.0)] {
                let target = DVec3::new(x, y, 0.0);
                let hits = ts.intersect_all(&Ray::new(target - d * 2.0, d));
                assert_eq!(hits.len(), 1, "through ({x}, {y}) along {d}: {hits:?}");
                assert!((hits[0].point - target).length() < 1e-9);
            }
        }
    }
}

#[test]
fn a_millimetre_model_far_from_the_origin_keeps_relative_accuracy() {
    let offset = DVec3::splat(1e4);
    let near: Vec<_> = blob()
        .into_iter()
        .map(|mut p| {
            p.cp.iter_mut().for_each(|c| *c *= 50.0);
            p
        })
        .collect();
    let far: Vec<_> = near
        .iter()
        .map(|p| {
            let mut q = *p;
            q.cp.iter_mut().for_each(|c| *c += offset);
            q
        })
        .collect();
    let (tn, tf) = (trace_scene(&near), trace_scene(&far));
    let mut worst: f64 = 0.0;
    for k in 0..20_000u64 {
        let mut rng = Rng(k + 11);
        let o = rng.direction() * rng.range(0.0, 10.0);
        let d = rng.direction();
        let hn = tn.intersect(&Ray::new(o, d)).expect("near model: hit from inside");
        let hf = tf.intersect(&Ray::new(o + offset, d)).expect("far model: hit from inside");
        worst = worst.max(((hf.point - offset) - hn.point).length());
    }
    // 1e-8 of the model's 100 mm size, where f64 resolves 2e-12 mm at 1e4 mm.
    assert!(worst < 1e-6, "far model deviates by {worst} mm");
}

#[test]
fn fixed_and_flatness_subdivision_agree() {
    let patches = blob();
    let scene = freeform_tests::scene_of(&patches);
    let fixed = TraceScene::build(
        &scene,
        &GeometrySettings {
            subdivision: renderer::geometry::subpatch::Subdivision::Fixed { level: 3 },
            ..Default::default()
        },
    );
    let flat = TraceScene::build(&scene, &GeometrySettings::default());
    for k in 0..20_000u64 {
        let mut rng = Rng(k * 31 + 5);
        let o = rng.direction() * 3.0;
        let r = Ray::new(o, rng.direction() * 0.3 - o);
        match (fixed.intersect(&r), flat.intersect(&r)) {
            (Some(a), Some(b)) => assert!((a.point - b.point).length() < 1e-8, "ray {k}"),
            (None, None) => {}
            (a, b) => panic!("ray {k}: fixed {a:?} flat {b:?}"),
        }
    }
}
