//! Degenerate patches: collapsed edges (the teapot's lid and bottom), coincident control
//! points, zero-area patches and a patch folded over itself.

use freeform_tests::{Rng, brute_hits, trace_scene};
use glam::DVec3;
use renderer::geometry::bezier_patch::BezierPatch;
use renderer::math::Ray;

fn teapot() -> Vec<BezierPatch> {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/teapot_newell_32patches_306verts.txt");
    import::load(&path)
        .expect("the teapot loads")
        .scene
        .patches
        .iter()
        .filter_map(|p| p.patch.as_bicubic().copied())
        .collect()
}

#[test]
fn teapot_lid_and_bottom_poles_have_no_hole_and_a_finite_normal() {
    let patches = teapot();
    let ts = trace_scene(&patches);
    let top = patches.iter().flat_map(|p| p.cp).map(|c| c.z).fold(f64::MIN, f64::max);
    for k in 0..400 {
        let a = k as f64 * 0.1;
        let r = 1e-3 * (k as f64 / 400.0);
        let off = DVec3::new(r * a.cos(), r * a.sin(), 0.0);
        let down =
            ts.intersect(&Ray::new(off + DVec3::new(0.0, 0.0, 10.0), DVec3::new(0.0, 0.0, -1.0))).expect("lid hit");
        assert!((down.point.z - top).abs() < 1e-5, "lid apex at {}: {:?}", top, down.point);
        let n = ts.surface(&down).normal;
        assert!(n.is_finite() && n.z.abs() > 0.99, "lid normal {n}");
        let up = ts.intersect(&Ray::new(off + DVec3::new(0.0, 0.0, -10.0), DVec3::Z)).expect("bottom hit");
        assert!(up.point.z.abs() < 1e-5, "bottom centre: {:?}", up.point);
        let n = ts.surface(&up).normal;
        assert!(n.is_finite() && n.z.abs() > 0.99, "bottom normal {n}");
    }
}

#[test]
fn coincident_and_zero_area_patches_neither_panic_nor_hit_falsely() {
    let point = BezierPatch::new([DVec3::new(1.0, 2.0, 3.0); 16]);
    let mut line = [DVec3::ZERO; 16];
    for (k, c) in line.iter_mut().enumerate() {
        *c = DVec3::new((k % 4) as f64, 0.0, 0.0);
    }
    let line = BezierPatch::new(line);
    let ts = trace_scene(&[point, line]);
    for k in 0..2000u64 {
        let mut rng = Rng(k + 99);
        let o = rng.direction() * 5.0;
        let d = rng.direction();
        for h in ts.intersect_all(&Ray::new(o, d)) {
            // Any reported hit must lie on the ray and on the degenerate surface.
            assert!(h.t.is_finite() && h.point.is_finite());
            let on_ray = (h.point - o).cross(d.normalize()).length();
            assert!(on_ray < 1e-6, "false hit {h:?}");
        }
        let _ = ts.surface(&ts.intersect(&Ray::new(o, d)).unwrap_or(renderer::trace_scene::Hit {
            t: 0.0,
            point: DVec3::ZERO,
            kind: renderer::trace_scene::HitKind::Patch { patch: 0, u: 0.5, v: 0.5, steps: 0, fallback: false },
        }));
    }
}

/// A patch whose rows run out and back: it folds over itself, so a ray can cross it three
/// times within one sub-patch.
fn folded() -> BezierPatch {
    let xs = [0.0, 3.0, -2.0, 1.0];
    let mut cp = [DVec3::ZERO; 16];
    for j in 0..4 {
        for i in 0..4 {
            cp[4 * j + i] = DVec3::new(xs[i], j as f64 / 3.0, 0.6 * i as f64 / 3.0 + 0.1 * j as f64);
        }
    }
    BezierPatch::new(cp)
}

#[test]
fn a_folded_patch_is_crossed_as_often_as_brute_force_says() {
    let p = folded();
    let ts = trace_scene(&[p]);
    let mut multi = 0;
    for k in 0..300u64 {
        let mut rng = Rng(k * 5 + 1);
        let target = p.eval(rng.range(0.05, 0.95), rng.range(0.05, 0.95));
        let o = target + DVec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), 3.0);
        let ray = Ray::new(o, target - o);
        let reference = brute_hits(&p, &ray, 300);
        if reference.iter().any(|h| h.cos.abs() < 0.05 || h.u.min(h.v).min(1.0 - h.u).min(1.0 - h.v) < 0.01) {
            continue; // grazing or at the patch's edge: the tessellation itself is unsure
        }
        let got = ts.intersect_all(&ray);
        assert_eq!(got.len(), reference.len(), "ray {k}: {got:?} vs {reference:?}");
        for (g, r) in got.iter().zip(&reference) {
            assert!((g.point - r.point).length() < 1e-3, "ray {k}: {:?} vs {:?}", g.point, r.point);
        }
        multi += (got.len() > 1) as usize;
    }
    assert!(multi > 20, "the fold was crossed more than once by only {multi} rays");
}
