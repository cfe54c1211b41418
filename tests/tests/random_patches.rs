//! Property test: on random patches, every hit agrees with a dense brute-force reference, and
//! no reference hit is missed.

use freeform_tests::{brute_hits, trace_scene};
use glam::DVec3;
use proptest::prelude::*;
use renderer::geometry::bezier_patch::BezierPatch;
use renderer::math::Ray;

fn patch_strategy() -> impl Strategy<Value = BezierPatch> {
    (prop::collection::vec(-0.7f64..0.7, 16), prop::collection::vec(-0.25f64..0.25, 32)).prop_map(|(z, j)| {
        let mut cp = [DVec3::ZERO; 16];
        for k in 0..16 {
            let (i, r) = ((k % 4) as f64, (k / 4) as f64);
            cp[k] = DVec3::new(i / 3.0 + j[2 * k] * 0.3, r / 3.0 + j[2 * k + 1] * 0.3, z[k]);
        }
        BezierPatch::new(cp)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn hits_agree_with_brute_force(
        p in patch_strategy(),
        u in 0.05f64..0.95, v in 0.05f64..0.95,
        dx in -0.8f64..0.8, dy in -0.8f64..0.8, up in prop::bool::ANY,
    ) {
        let ts = trace_scene(&[p]);
        let target = p.eval(u, v);
        let d = DVec3::new(dx, dy, if up { 1.0 } else { -1.0 });
        let ray = Ray::new(target - d * 3.0, d);
        let reference = brute_hits(&p, &ray, 256);
        let got = ts.intersect_all(&ray);
        let unsure = |cos: f64, u: f64, v: f64| cos.abs() < 0.05 || u.min(v).min(1.0 - u).min(1.0 - v) < 0.01;
        // Every clear reference hit is found.
        for r in reference.iter().filter(|r| !unsure(r.cos, r.u, r.v)) {
            prop_assert!(got.iter().any(|g| (g.point - r.point).length() < 2e-3), "missed {r:?}; got {got:?}");
        }
        // Every hit lies on the ray and on the surface, and is in the reference unless grazing.
        for g in &got {
            let renderer::trace_scene::HitKind::Patch { u: gu, v: gv, .. } = g.kind else { unreachable!() };
            prop_assert!((p.eval(gu, gv) - g.point).length() < 1e-12);
            prop_assert!((g.point - ray.origin).cross(d.normalize()).length() < 1e-7, "off the ray: {g:?}");
            let n = p.normal(gu, gv).unwrap_or(DVec3::Z);
            if !unsure(n.dot(d.normalize()), gu, gv) {
                prop_assert!(reference.iter().any(|r| (g.point - r.point).length() < 2e-3), "false hit {g:?}; reference {reference:?}");
            }
        }
    }
}
