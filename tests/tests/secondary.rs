//! Rays that start on a surface (reflection and shadow rays): no false hit at the origin,
//! but a thin shell 1e-4 away is found.

use freeform_tests::{Rng, trace_scene};
use glam::DVec3;
use renderer::geometry::bezier_patch::BezierPatch;
use renderer::math::Ray;

fn wavy(z_offset: f64) -> BezierPatch {
    let mut cp = [DVec3::ZERO; 16];
    for j in 0..4 {
        for i in 0..4 {
            let z = 0.25 * ((i as f64 * 1.3).sin() + (j as f64 * 0.7).cos());
            cp[4 * j + i] = DVec3::new(i as f64 / 3.0, j as f64 / 3.0, z + z_offset);
        }
    }
    BezierPatch::new(cp)
}

#[test]
fn rays_leaving_a_surface_do_not_hit_their_origin() {
    let p = wavy(0.0);
    let ts = trace_scene(&[p]);
    let eps = ts.self_epsilon();
    for k in 0..20_000u64 {
        let mut rng = Rng(k + 1);
        let (u, v) = (rng.range(0.0, 1.0), rng.range(0.0, 1.0));
        let o = p.eval(u, v);
        let n = p.normal(u, v).expect("regular");
        // Any direction on the normal's side, down to grazing.
        let mut d = rng.direction();
        if d.dot(n) < 0.0 {
            d = -d;
        }
        let d = (d + n * 1e-3).normalize();
        let hits = ts.intersect_all(&Ray::new(o, d).with_range(eps, f64::INFINITY));
        for h in &hits {
            assert!(h.t > 1e-6, "ray {k} from ({u}, {v}) hit its origin: {h:?}");
        }
    }
}

#[test]
fn a_thin_shell_1e_4_away_is_found() {
    let (lower, upper) = (wavy(0.0), wavy(1e-4));
    let ts = trace_scene(&[lower, upper]);
    let eps = ts.self_epsilon();
    for k in 0..20_000u64 {
        let mut rng = Rng(k + 7);
        let (u, v) = (rng.range(0.02, 0.98), rng.range(0.02, 0.98));
        let o = lower.eval(u, v);
        let hit = ts.intersect(&Ray::new(o, DVec3::Z).with_range(eps, f64::INFINITY)).expect("the shell above");
        assert!((hit.t - 1e-4).abs() < 1e-9, "ray {k}: t = {}", hit.t);
        assert!(ts.intersect(&Ray::new(o, -DVec3::Z).with_range(eps, f64::INFINITY)).is_none(), "ray {k} downwards");
    }
}
