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

#[test]
fn rays_leaving_a_sharp_edge_do_not_hit_the_neighbouring_patch() {
    // The blob's faces meet at creases. A primary ray that lands on a shared edge may land a
    // hair outside its patch (the edge margin); a shadow ray from there must not see the
    // neighbour's polynomial extension just beyond the neighbour's edge.
    use freeform_tests::blob;
    let patches = blob();
    let ts = trace_scene(&patches);
    let eps = ts.self_epsilon();
    let mut checked = 0;
    for k in 0..4_000u64 {
        let mut rng = Rng(k + 17);
        let p = &patches[(k % 6) as usize];
        let s = rng.range(0.02, 0.98);
        let (u, v) = [(s, 0.0), (s, 1.0), (0.0, s), (1.0, s)][(k / 6 % 4) as usize];
        let target = p.eval(u, v);
        let eye = target * 3.0 + rng.direction() * 0.5;
        let Some(hit) = ts.intersect(&Ray::new(eye, target - eye)) else { continue };
        let n = ts.surface(&hit).normal;
        let n = if n.dot(eye - hit.point) < 0.0 { -n } else { n };
        for _ in 0..8 {
            let mut d = rng.direction();
            if d.dot(n) < 0.0 {
                d = -d;
            }
            if d.dot(n) < 0.05 || d.dot(hit.point.normalize()) < 0.05 {
                continue; // grazing: the neighbouring face may truly be in the way
            }
            checked += 1;
            let shadow = Ray::new(hit.point + n * 4.0 * eps, d).with_range(eps, f64::INFINITY);
            assert!(!ts.occluded(&shadow), "ray {k}: from {:?} along {d}: {:?}", hit, ts.intersect(&shadow));
        }
    }
    assert!(checked > 10_000, "only {checked} shadow rays checked");
}
