//! Grazing rays at silhouettes: rays within 1e-6 to 1e-3 of tangent to an exactly
//! represented paraboloid agree with the closed-form answer, hit or miss.

use freeform_tests::{Rng, paraboloid, paraboloid_hits, trace_scene};
use glam::DVec3;
use renderer::math::Ray;

#[test]
fn near_tangent_rays_agree_with_the_closed_form() {
    let ts = trace_scene(&[paraboloid()]);
    let mut checked = 0;
    for k in 0..20_000u64 {
        let mut rng = Rng(k * 13 + 7);
        let (x0, y0) = (rng.range(-0.8, 0.8), rng.range(-0.8, 0.8));
        let p = DVec3::new(x0, y0, x0 * x0 + y0 * y0);
        let n = DVec3::new(-2.0 * x0, -2.0 * y0, 1.0).normalize();
        let tangent = n.cross(rng.direction()).normalize();
        let delta = [1e-6, 1e-5, 1e-4, 1e-3][(k % 4) as usize] * if k % 8 < 4 { 1.0 } else { -1.0 };
        let o = p + n * delta - tangent * 3.0;
        let expect = paraboloid_hits(o, tangent);
        // Skip hits within 1e-6 of the domain's edge, where both answers are legitimate.
        if expect.iter().any(|&t| {
            let q = o + tangent * t;
            1.0 - q.x.abs() < 1e-6 || 1.0 - q.y.abs() < 1e-6
        }) {
            continue;
        }
        checked += 1;
        let got = ts.intersect_all(&Ray::new(o, tangent));
        assert_eq!(got.len(), expect.len(), "ray {k} (offset {delta}): got {got:?}, expected t = {expect:?}");
        // Close to tangency the root's t is ill-conditioned: sqrt(tolerance / curvature).
        let tol = 1e-9 / delta.abs().sqrt() + 1e-9;
        for (g, e) in got.iter().zip(&expect) {
            assert!((g.t - e).abs() < tol, "ray {k} (offset {delta}): t {} vs {e}", g.t);
        }
        let closest = ts.intersect(&Ray::new(o, tangent));
        assert_eq!(closest.map(|h| h.t).is_some(), !expect.is_empty(), "ray {k}: closest-hit query");
        // The closest-hit query finds the same root as the search for all of them, not a
        // point Newton stopped at within its tolerance of the ray, short of the root.
        if let (Some(c), Some(first)) = (closest, got.first()) {
            assert!((c.t - first.t).abs() <= 1e-12 * (1.0 + first.t), "ray {k}: closest t {} vs {}", c.t, first.t);
        }
    }
    assert!(checked > 15_000, "only {checked} rays checked");
}

#[test]
fn rays_through_the_interior_match_the_closed_form() {
    let ts = trace_scene(&[paraboloid()]);
    for k in 0..50_000u64 {
        let mut rng = Rng(k * 17 + 3);
        let o = DVec3::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-1.0, 4.0));
        let target = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(0.0, 2.0));
        let d = target - o;
        let expect = paraboloid_hits(o, d);
        if expect.iter().any(|&t| {
            let q = o + d * t;
            1.0 - q.x.abs() < 1e-6 || 1.0 - q.y.abs() < 1e-6
        }) {
            continue;
        }
        let got = ts.intersect_all(&Ray::new(o, d));
        let ok = got.len() == expect.len() && got.iter().zip(&expect).all(|(g, e)| (g.t - e).abs() < 1e-7 * (1.0 + e));
        assert!(ok, "ray {k}: got {got:?}, expected t = {expect:?}");
    }
}

#[test]
fn rays_from_very_far_keep_their_hits() {
    // The lines x = 0.3, y = 0.4 (down the z axis) and y = z = 0.5 (along x), exact in binary,
    // started 1e16 away: the ray planes through such an origin lost every digit of the scene
    // (hits off by units). Restarted near the scene on the same line, they agree with the
    // closed form to rounding.
    let ts = trace_scene(&[paraboloid()]);
    for far in [1e6, 1e12, 1e16, 1e300] {
        let down = Ray::new(DVec3::new(0.3, 0.4, far), DVec3::NEG_Z);
        let h = ts.intersect(&down).expect("hit from above");
        assert!((h.point - DVec3::new(0.3, 0.4, 0.25)).length() < 1e-14, "from {far}: {:?}", h.point);
        assert!(((far - h.t) - 0.25).abs() <= 0.25 + far * 1e-15, "t {} from {far}", h.t);
        let across = Ray::new(DVec3::new(far, 0.5, 0.5), DVec3::NEG_X);
        let all = ts.intersect_all(&across);
        assert_eq!(all.len(), 2, "from {far}: {all:?}");
        assert!((all[0].point - DVec3::new(0.5, 0.5, 0.5)).length() < 1e-14, "{:?}", all[0].point);
        assert!((all[1].point - DVec3::new(-0.5, 0.5, 0.5)).length() < 1e-14, "{:?}", all[1].point);
        assert!(ts.occluded(&across));
        assert!(!ts.occluded(&Ray::new(DVec3::new(far, 0.5, 3.0), DVec3::NEG_X)));
    }
}
