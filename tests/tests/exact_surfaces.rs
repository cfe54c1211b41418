//! Exact CAD surfaces: rational Bézier patches traced at their own degree and weights.
//!
//! - A sphere of eight rational biquadratic octants (poles are collapsed edges) against the
//!   closed-form ray/sphere answer: random, grazing and inside-out rays.
//! - The OCC models imported exact (the default) against the subdivision-only reference at
//!   tolerance 1e-13: camera rays, random rays at surface points, grazing rays 1e-7 to 1e-3 of
//!   the diagonal off the surface, and rays aimed 1e-7 to 1e-4 of the trim domain inside and
//!   outside trim edges.
//! - Bad NURBS input (weights <= 0 or NaN, degree above 25, decreasing or NaN knots) named
//!   with its entity and D line, never a panic.

use std::path::Path;

use freeform_tests::{IgesEntity as E, Rng, iges_file};
use glam::{DVec2, DVec3, DVec4};
use renderer::camera::Camera;
use renderer::geometry::patch::Patch;
use renderer::geometry::rational_patch::RationalPatch;
use renderer::intersect::IntersectSettings;
use renderer::math::Ray;
use renderer::scene::{Scene, ScenePatch};
use renderer::trace_scene::{GeometrySettings, Hit, TraceScene};

/// Octant `k` of the sphere of radius `r` (4 around the z axis, 2 hemispheres): the quarter
/// circle from the pole to the equator revolved by 90 degrees, weights `w_i w_j`.
fn sphere(r: f64) -> Vec<Patch> {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let arc = [(DVec2::new(1.0, 0.0), 1.0), (DVec2::new(1.0, 1.0), h), (DVec2::new(0.0, 1.0), 1.0)];
    let mut out = Vec::new();
    for k in 0..8 {
        let (quadrant, up) = (k % 4, if k < 4 { 1.0 } else { -1.0 });
        let rot = glam::DMat2::from_angle(quadrant as f64 * std::f64::consts::FRAC_PI_2);
        let mut cp = Vec::new();
        for (g, gw) in arc {
            // Generatrix: (radius, height) from the equator (1, 0) to the pole (0, 1).
            for (c, cw) in arc {
                let xy = rot * c * g.x * r;
                let w = gw * cw;
                cp.push((DVec3::new(xy.x, xy.y, up * g.y * r) * w).extend(w));
            }
        }
        out.push(RationalPatch::new([2, 2], cp).expect("a valid net").into());
    }
    out
}

fn trace(patches: &[Patch]) -> TraceScene {
    let scene = Scene::from(renderer::scene::Geometry {
        patches: patches.iter().map(|p| ScenePatch { patch: p.clone(), material: 0 }).collect(),
        ..Default::default()
    });
    TraceScene::build(&scene, &GeometrySettings::default())
}

fn sphere_hits(o: DVec3, d: DVec3, r: f64) -> Vec<f64> {
    let (a, b, c) = (d.dot(d), 2.0 * o.dot(d), o.dot(o) - r * r);
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return Vec::new();
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let mut t = vec![q / a, c / q];
    t.sort_by(f64::total_cmp);
    t.retain(|&t| t > 0.0);
    t
}

#[test]
fn the_rational_sphere_is_a_sphere() {
    let r = 2.0;
    for p in sphere(r) {
        for k in 0..=20 {
            for j in 0..=20 {
                let (u, v) = (k as f64 / 20.0, j as f64 / 20.0);
                let q = p.eval(u, v);
                assert!((q.length() - r).abs() < 1e-15 * r, "radius {} at {u},{v}", q.length());
                let n = p.normal(u, v).expect("a normal everywhere, poles included");
                assert!(n.dot(q / r).abs() > 1.0 - 1e-9, "normal {n} at {q}");
            }
        }
    }
}

#[test]
fn rays_at_the_rational_sphere_match_the_closed_form() {
    let r = 2.0;
    let ts = trace(&sphere(r));
    let (mut checked, mut inside) = (0, 0);
    for k in 0..20_000u64 {
        let mut rng = Rng(k * 31 + 5);
        // From outside at random points (poles and octant seams included), or from inside.
        let from_inside = k % 5 == 0;
        let o = if from_inside { rng.direction() * rng.range(0.0, 1.9) } else { rng.direction() * rng.range(3.0, 8.0) };
        let target = rng.direction() * r * rng.range(0.0, 1.2);
        let d = (target - o).normalize();
        let expect = sphere_hits(o, d, r);
        // Within 1e-9 of tangency both answers are legitimate.
        let closest_approach = (o - d * o.dot(d)).length();
        if (closest_approach - r).abs() < 1e-9 * r {
            continue;
        }
        checked += 1;
        inside += from_inside as usize;
        let got: Vec<Hit> = ts.intersect_all(&Ray::new(o, d));
        let ok = got.len() == expect.len()
            && got
                .iter()
                .zip(&expect)
                .all(|(g, e)| (g.t - e).abs() < 1e-9 * r && (g.point.length() - r).abs() < 1e-12 * r);
        assert!(ok, "ray {k} from {o} along {d}: got {got:?}, expected t = {expect:?}");
        let closest = ts.intersect(&Ray::new(o, d)).map(|h| h.t);
        assert_eq!(closest.is_some(), !expect.is_empty(), "ray {k}: closest hit");
        if let (Some(t), Some(e)) = (closest, expect.first()) {
            assert!((t - e).abs() < 1e-9 * r, "ray {k}: closest t {t} vs {e}");
        }
        assert_eq!(ts.occluded(&Ray::new(o, d)), !expect.is_empty(), "ray {k}: any hit");
    }
    assert!(checked > 19_000 && inside > 3_000, "{checked} rays checked, {inside} from inside");
}

#[test]
fn grazing_rays_at_the_rational_sphere_match_the_closed_form() {
    let r = 1.0;
    let ts = trace(&sphere(r));
    for k in 0..20_000u64 {
        let mut rng = Rng(k * 7 + 1);
        let n = rng.direction();
        let tangent = n.cross(rng.direction()).normalize();
        let delta = [1e-7, 1e-6, 1e-5, 1e-4, 1e-3][(k % 5) as usize] * if k % 10 < 5 { 1.0 } else { -1.0 };
        let o = n * (r + delta) - tangent * 3.0;
        let expect = sphere_hits(o, tangent, r);
        let got = ts.intersect_all(&Ray::new(o, tangent));
        assert_eq!(got.len(), expect.len(), "ray {k} (offset {delta}): got {got:?}, expected t = {expect:?}");
        // Near tangency t is ill-conditioned, the point is not: it lies on the sphere.
        let tol = 1e-9 / delta.abs().sqrt() + 1e-9;
        for (g, e) in got.iter().zip(&expect) {
            assert!((g.t - e).abs() < tol, "ray {k} (offset {delta}): t {} vs {e}", g.t);
            assert!((g.point.length() - r).abs() < 1e-12, "ray {k}: point off the sphere by {}", g.point.length() - r);
        }
    }
}

/// The fast intersector against the subdivision-only reference on the OCC models: every hit
/// point within 1e-9 of the diagonal, hit or miss the same away from silhouettes.
#[test]
fn occ_models_traced_exact_agree_with_the_subdivision_reference() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/occ");
    let mut report = Vec::new();
    for name in ["bottle.igs", "bracket.igs", "carbody.igs", "holeplate.igs", "knob.igs"] {
        let loaded = import::load(&root.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let scene = &loaded.scene;
        assert!(scene.patches.iter().any(|p| matches!(p.patch, Patch::Rational(_)) || name == "holeplate.igs"));
        let fast = TraceScene::build(scene, &GeometrySettings::default());
        let reference_settings = GeometrySettings { intersect: IntersectSettings::reference(), ..Default::default() };
        let reference = TraceScene::build(scene, &reference_settings);
        let diag = fast.bounds.diagonal();
        let mut rays = Vec::new();
        // Camera rays, 40 x 30, from an oblique corner.
        let cam = Camera::framing(&fast.bounds, DVec3::new(1.0, 0.7, 1.3), DVec3::Y, 40.0).frame(40, 30);
        rays.extend((0..40 * 30).map(|k| cam.ray((k % 40) as f64 + 0.5, (k / 40) as f64 + 0.5)));
        // Random rays aimed at points of the surfaces (kept or trimmed away) from outside.
        let mut rng = Rng(name.len() as u64 * 1_000_003);
        for _ in 0..600 {
            let p = &scene.patches[(rng.next_f64() * scene.patches.len() as f64) as usize].patch;
            let target = p.eval(rng.next_f64(), rng.next_f64());
            let o = target + rng.direction() * diag;
            rays.push(Ray::new(o, target - o));
        }
        // Rays along the normal at points 1e-7 .. 1e-4 of the domain inside and outside trim edges.
        for pt in &scene.patch_trims {
            let surface = &scene.trim_surfaces[pt.surface as usize];
            let p = &scene.patches[pt.patch as usize].patch;
            let span = DVec2::new(pt.s[1] - pt.s[0], pt.t[1] - pt.t[0]);
            for seg in surface.loops.iter().flat_map(|l| &l.segments).take(40) {
                let x = rng.next_f64();
                let (a, b) = (seg.eval((x - 1e-6).max(0.0)), seg.eval((x + 1e-6).min(1.0)));
                let normal = (b - a).perp().normalize_or_zero();
                let delta = 10f64.powf(rng.range(-7.0, -4.0)) * if rng.next_f64() < 0.5 { 1.0 } else { -1.0 };
                let st = seg.eval(x) + normal * delta * span.length();
                let uv = (st - DVec2::new(pt.s[0], pt.t[0])) / span;
                if !(0.0..=1.0).contains(&uv.x) || !(0.0..=1.0).contains(&uv.y) {
                    continue;
                }
                let Some(n) = p.normal(uv.x, uv.y) else { continue };
                let target = p.eval(uv.x, uv.y);
                rays.push(Ray::new(target + n * (0.3 * diag), -n));
            }
        }
        // Grazing rays: along a tangent, 1e-7 to 1e-3 of the diagonal off the surface (either side).
        for k in 0..300 {
            let p = &scene.patches[(rng.next_f64() * scene.patches.len() as f64) as usize].patch;
            let (u, v) = (rng.range(0.05, 0.95), rng.range(0.05, 0.95));
            let Some(n) = p.normal(u, v) else { continue };
            let tangent = n.cross(rng.direction()).normalize_or_zero();
            let delta = [1e-7, 1e-5, 1e-3][k % 3] * if k % 6 < 3 { 1.0 } else { -1.0 } * diag;
            let o = p.eval(u, v) + n * delta - tangent * (0.5 * diag);
            rays.push(Ray::new(o, tangent));
        }
        let (mut hits, mut disagree, mut worst) = (0usize, 0usize, 0.0f64);
        for ray in &rays {
            let (f, r) = (fast.intersect(ray), reference.intersect(ray));
            // Any hit as closest hit: they may differ only where the reference's first hit is
            // seen edge-on.
            if fast.occluded(ray) != r.is_some() {
                let edge_on = r.is_some_and(|h| reference.surface(&h).normal.dot(ray.dir.normalize()).abs() <= 1e-3);
                disagree += !edge_on as usize;
            }
            match (f, r) {
                (Some(f), Some(r)) => {
                    hits += 1;
                    let e = (f.point - r.point).length();
                    // Two surfaces meeting at an edge or a fold seen edge-on: both are right
                    // when the points lie on the same ray within the tolerance.
                    if e > 1e-9 * diag && (f.t - r.t).abs() * ray.dir.length() > 1e-9 * diag {
                        disagree += 1;
                    } else {
                        worst = worst.max(e / diag);
                    }
                }
                (None, None) => {}
                (f, r) => {
                    // Hit or miss may differ only at a silhouette: where the hit's surface is
                    // seen edge-on.
                    let h = f.or(r).expect("one hit");
                    let s = if f.is_some() { fast.surface(&h) } else { reference.surface(&h) };
                    let cos = s.normal.dot(ray.dir.normalize()).abs();
                    if cos > 1e-3 {
                        disagree += 1;
                    }
                }
            }
        }
        report.push(format!(
            "{name}: {} rays, {hits} hits, worst {worst:.1e} of the diagonal, {disagree} disagree",
            rays.len()
        ));
        assert!(hits > rays.len() / 4, "{}", report.join("\n"));
        assert!(worst <= 1e-9 && disagree == 0, "{}", report.join("\n"));
    }
    println!("{}", report.join("\n"));
}

#[test]
fn a_root_newton_leaves_a_piece_for_is_still_found() {
    // A random ray of the bench aimed at a point of the beetle hood's patch 45 (rational 5 x 6),
    // which it crosses twice 0.62 units apart at a grazing angle. On the piece holding the aimed
    // point the corners' bilinear patch gave no start, and Newton from the piece's centre ran
    // to the other root, a quarter of the patch away: the piece crosses the ray once, so that
    // was taken for "no hit here", and the farther root was returned.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/iges/beetle_front_hood.igs");
    let scene = import::load(&root).expect("beetle hood").scene;
    let mut notes = Vec::new();
    let fast = import::cache::trace_scene(&scene, None, &mut notes).expect("fits");
    let ray = Ray::new(
        DVec3::new(1491.604500967634, -287.87127682355754, 2482.897405939711),
        DVec3::new(-1463.8214145693703, 805.2982642956506, -1770.2503305834082),
    );
    let mut reference = import::cache::trace_scene(&scene, None, &mut notes).expect("fits");
    reference.settings.intersect = IntersectSettings::reference();
    let (f, r) = (fast.intersect(&ray).expect("a hit"), reference.intersect(&ray).expect("a hit"));
    assert!((r.t - 1.0).abs() < 1e-12, "the reference hits the aimed point: {r:?}");
    assert!((f.point - r.point).length() < 1e-9 * fast.bounds.diagonal(), "{f:?}\n{r:?}");
}

fn import_text(entities: &[E]) -> (usize, Vec<String>) {
    let path = Path::new("bad_nurbs.igs");
    match import::iges::parse_iges(iges_file(entities).as_bytes(), path, &import::iges::Options::default()) {
        Ok(r) => (r.scene.patches.len(), r.warnings),
        Err(e) => (0, vec![e.to_string()]),
    }
}

#[test]
fn bad_nurbs_are_named_with_their_entity_and_d_line() {
    // A bilinear rational 128 (K1 = K2 = M1 = M2 = 1), weights and knots substituted.
    let surface = |knots: &str, weights: &str| {
        format!("1,1,1,1,0,0,0,0,0,{knots},0.,0.,1.,1.,{weights},0.,0.,0.,1.,0.,0.,0.,1.,0.,1.,1.,0.,0.,1.,0.,1.")
    };
    let good = surface("0.,0.,1.,1.", "1.,1.,1.,1.");
    assert_eq!(import_text(&[E::new(128, 0, &good)]).0, 1, "the good surface imports");
    let cases = [
        (surface("0.,0.,1.,1.", "1.,0.,1.,1."), "weight 1 is 0"),
        (surface("0.,0.,1.,1.", "1.,-2.,1.,1."), "weight 1 is -2"),
        (surface("0.,0.,1.,1.", "1.,1.,NaN,1."), "`NaN` is not a number"),
        (surface("0.,0.,1.,0.5", "1.,1.,1.,1."), "knots decrease"),
        (surface("0.,NaN,1.,1.", "1.,1.,1.,1."), "`NaN` is not a number"),
        (surface("0.,0.,1.,1.", "1.,1.,1.e999,1."), "`1.e999` is not a number"),
        ("26,1,26,1,0,0,0,0,0,0.".to_string(), "degree 26"),
    ];
    for (params, want) in cases {
        let (patches, warnings) = import_text(&[E::new(128, 0, &params)]);
        assert_eq!(patches, 0, "{want}: nothing imported");
        let text = warnings.join("\n");
        assert!(text.contains("D 1") && text.contains(want), "{want}: {text}");
    }
}

#[test]
fn bad_rational_nets_are_refused_by_the_renderer() {
    let net = |w: f64| {
        vec![DVec4::new(0.0, 0.0, 0.0, 1.0), DVec4::new(1.0, 0.0, 0.0, w), DVec4::new(0.0, 1.0, 0.0, 1.0), DVec4::ONE]
    };
    assert!(RationalPatch::new([1, 1], net(1.0)).is_ok());
    for w in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = RationalPatch::new([1, 1], net(w)).expect_err("refused");
        assert!(e.to_string().contains("control point 1"), "{e}");
    }
}

/// Rays leaving a surface along its tangent plane (the issue: a ray started on the surface
/// itself finds it again at t ~ 1e-8, where a tangent ray is still within rounding of it).
/// Rays made by `TraceScene::leave`, as the shading makes them, to either side: the sphere's
/// tangent lines touch it only at the hit, so from outside there is nothing to hit and from
/// inside the exit lies at sqrt(2 r 4 eps) ~ 1e-4 r; on the teapot (bicubic) and the knob
/// (rational, trimmed) no re-hit comes within 1e-6 of the diagonal.
#[test]
fn tangent_rays_leaving_a_surface_do_not_hit_it_again() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models");
    let knob = import::load(&root.join("occ/knob.igs")).expect("knob").scene;
    let teapot = import::load(&root.join("teapot_newell_32patches_306verts.txt")).expect("teapot").scene;
    let sphere_scene = Scene::from(renderer::scene::Geometry {
        patches: sphere(1.0).into_iter().map(|patch| ScenePatch { patch, material: 0 }).collect(),
        ..Default::default()
    });
    for (name, scene) in [("sphere", sphere_scene), ("teapot", teapot), ("knob", knob)] {
        let ts = TraceScene::build(&scene, &GeometrySettings::default());
        let (c, diag) = (ts.bounds.center(), ts.bounds.diagonal());
        let (mut left, mut raw_rehits, mut nearest) = (0, 0, f64::INFINITY);
        for k in 0..3_000u64 {
            let mut rng = Rng(k * 13 + 5);
            let o = c - rng.direction() * diag;
            let Some(h) = ts.intersect(&Ray::new(o, (c + rng.direction() * 0.3 * diag - o).normalize())) else {
                continue;
            };
            let n = ts.surface(&h).geometric_normal;
            let tangent = n.cross(rng.direction()).normalize_or_zero();
            if tangent == DVec3::ZERO {
                continue;
            }
            let raw = Ray::new(h.point, tangent).with_range(ts.self_epsilon(), f64::INFINITY);
            raw_rehits += ts.intersect(&raw).is_some_and(|a| a.t < 1e-6 * diag) as usize;
            for side in [n, -n] {
                left += 1;
                let outward = name == "sphere" && side.dot(h.point) > 0.0;
                match ts.intersect(&ts.leave(&h, side, tangent, f64::INFINITY).ray) {
                    Some(again) if outward => panic!("sphere: a tangent ray from outside hit at t = {:e}", again.t),
                    Some(again) => nearest = nearest.min(again.t),
                    None => {}
                }
            }
        }
        eprintln!(
            "{name}: {left} tangent rays, nearest re-hit {:.2e} x diagonal; from the hit point itself \
             {raw_rehits} re-hits within 1e-6",
            nearest / diag
        );
        assert!(left > 2_000, "{name}: {left}");
        assert!(nearest > 1e-6 * diag, "{name}: a tangent ray hit again at {:.3e} x diagonal", nearest / diag);
    }
}

/// Shadow rays leaving camera hits (`TraceScene::leave`) towards lights all around: the
/// departing query, which skips the piece a ray leaves where it cannot cross it again, gives
/// the same answer as the plain any-hit query on every ray, on the teapot and the OCC models,
/// and both agree with the subdivision-only reference's closest hit.
#[test]
fn departing_rays_skip_only_what_they_cannot_hit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models");
    let mut files = vec![root.join("teapot_newell_32patches_306verts.txt")];
    files.extend(["bottle.igs", "bracket.igs", "carbody.igs", "knob.igs"].map(|f| root.join("occ").join(f)));
    for file in files {
        let scene = import::load(&file).expect("model").scene;
        let ts = TraceScene::build(&scene, &GeometrySettings::default());
        let reference = TraceScene::build(
            &scene,
            &GeometrySettings { intersect: IntersectSettings::reference(), ..Default::default() },
        );
        let (c, diag) = (ts.bounds.center(), ts.bounds.diagonal());
        let cam = Camera::framing(&ts.bounds, DVec3::new(1.0, 0.7, 1.3), DVec3::Y, 40.0).frame(40, 40);
        let (mut rays, mut blocked) = (0, 0);
        for j in 0..40 {
            for i in 0..40 {
                let ray = cam.ray(i as f64 + 0.5, j as f64 + 0.5);
                let Some(h) = ts.intersect(&ray) else { continue };
                let n = ts.surface(&h).geometric_normal;
                let side = if n.dot(ray.dir) > 0.0 { -n } else { n };
                for k in 0..6u64 {
                    let light = c + Rng(k * 977 + (i * 40 + j) as u64).direction() * diag;
                    let d = ts.leave(&h, side, light - h.point, 1.0 - 1e-9);
                    let plain = ts.occluded(&d.ray);
                    assert_eq!(ts.occluded_departing(&d), plain, "{}: ray {i},{j} light {k}", file.display());
                    // And the reference's closest hit agrees, but where it is seen edge-on.
                    let r = reference.intersect(&d.ray);
                    let edge_on =
                        r.is_some_and(|h| reference.surface(&h).normal.dot(d.ray.dir.normalize()).abs() <= 1e-3);
                    assert!(plain == r.is_some() || edge_on, "{}: ray {i},{j} light {k}: {r:?}", file.display());
                    rays += 1;
                    blocked += plain as usize;
                }
            }
        }
        eprintln!("{}: {rays} shadow rays, {blocked} blocked", file.display());
        assert!(rays > 1_000 && blocked > 100 && blocked < rays, "{rays} rays, {blocked} blocked");
    }
}
