//! Surface analysis through the whole pipeline (issue 21): the zebra stripes a traced
//! cylinder shows against their closed form, and analysis modes switched on a built
//! `TraceScene` by its shading alone.

use glam::DVec3;
use renderer::analysis::{Analysis, CurvatureKind, Zebra};
use renderer::camera::Camera;
use renderer::geometry::patch::Patch;
use renderer::geometry::rational_patch::RationalPatch;
use renderer::math::Ray;
use renderer::render::{RenderSettings, render};
use renderer::scene::{Geometry, Scene, ScenePatch};
use renderer::shade::radiance;
use renderer::trace_scene::{GeometrySettings, TraceScene};

const S: f64 = std::f64::consts::FRAC_1_SQRT_2;
const R: f64 = 0.8;
const HEIGHT: f64 = 2.0;

/// A quarter of the cylinder of radius `R` about z from angle `a0` to `a0 + 90` degrees:
/// rational 2 x 1, exact.
fn quarter(a0: f64) -> Patch {
    let (s, c) = a0.to_radians().sin_cos();
    let rot = |x: f64, y: f64| DVec3::new(c * x - s * y, s * x + c * y, 0.0);
    let arc = [(rot(R, 0.0), 1.0), (rot(R, R), S), (rot(0.0, R), 1.0)];
    let mut cp = Vec::new();
    for z in [0.0, HEIGHT] {
        for (p, w) in arc {
            cp.push(((p + DVec3::Z * z) * w).extend(w));
        }
    }
    Patch::Rational(RationalPatch::new([2, 1], cp).expect("cylinder"))
}

/// The half cylinder facing +x.
fn half_cylinder() -> (Scene, TraceScene) {
    let patches = [-90.0, 0.0].map(|a| ScenePatch { patch: quarter(a), material: 0 }).to_vec();
    let scene = Scene::from(Geometry { patches, ..Default::default() });
    let ts = TraceScene::build(&scene, &GeometrySettings::default());
    (scene, ts)
}

/// The camera on the +x axis looking at the cylinder, parallel rays.
fn camera() -> Camera {
    Camera {
        orthographic: true,
        ..Camera::look_at(DVec3::new(5.0, 0.0, 1.0), DVec3::new(0.0, 0.0, 1.0), DVec3::Z, 40.0)
    }
}

fn ray_at(y: f64) -> Ray {
    Ray::new(DVec3::new(5.0, y, 1.0), DVec3::new(-1.0, 0.0, 0.0))
}

#[test]
fn zebra_stripes_on_a_cylinder_fall_where_the_closed_form_puts_them() {
    let (mut scene, ts) = half_cylinder();
    let count = 12;
    let zebra =
        Zebra { count, width: 0.5, follow_camera: false, angle: 0.0, direction: DVec3::Z, frame: [DVec3::ZERO; 2] };
    // Bars along the axis; the phase measured from the direction towards the camera (+x).
    scene.shading.analysis = Some(Analysis::Zebra(zebra).resolve(&ts, &camera(), 64, 64));
    let lit = |y: f64| radiance(&ts, &scene, &[], &ray_at(y), 1).x > 0.5;
    // A ray along -x meets the cylinder at angle theta (y = R sin theta); its reflection's
    // azimuth about z is 2 theta, so a stripe edge lies wherever 2 theta count / (2 pi) is a
    // multiple of 1/2: theta_k = k pi / (2 count).
    let mut edges = 0;
    for k in -(count as i32)..=count as i32 {
        let theta = k as f64 * std::f64::consts::PI / (2.0 * count as f64);
        let y = R * theta.sin();
        if y.abs() > 0.97 * R {
            continue;
        }
        // Bisect the transition between points 1e-4 R either side.
        let (mut a, mut b) = (y - 1e-4 * R, y + 1e-4 * R);
        let la = lit(a);
        assert_ne!(la, lit(b), "edge {k} at y = {y}: no transition");
        // Above the edge (larger theta) the period starts lit when k is even.
        assert_eq!(lit(b), k.rem_euclid(2) == 0, "edge {k}: the stripe's sense");
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if lit(m) == la { a = m } else { b = m }
        }
        assert!((0.5 * (a + b) - y).abs() < 1e-9 * R, "edge {k}: found at {}, closed form {y}", 0.5 * (a + b));
        edges += 1;
    }
    assert!(edges >= 20, "{edges} edges checked");
}

#[test]
fn switching_analysis_modes_changes_the_shading_only() {
    let (mut scene, ts) = half_cylinder();
    let cam = camera();
    let settings = RenderSettings { width: 48, height: 32, samples_per_pixel: 1 };
    let lit = render(&ts, &scene, &cam, &settings, &|_, _| {});
    let mut images = vec![lit.pixels.clone()];
    for name in Analysis::NAMES {
        let a = Analysis::named(name).expect("a mode").resolve(&ts, &cam, 48, 32);
        scene.shading.analysis = Some(a);
        // The same TraceScene, built once: the mode is the shading's.
        let img = render(&ts, &scene, &cam, &settings, &|_, _| {});
        assert!(images.iter().all(|other| *other != img.pixels), "{name} shows its own image");
        images.push(img.pixels);
    }
    // The cylinder's mean curvature is 1 / (2 R) everywhere: the automatic range is that.
    let a = Analysis::named("curvature").expect("mode").resolve(&ts, &cam, 48, 32);
    let Analysis::Curvature(c) = a else { unreachable!() };
    assert_eq!(c.kind, CurvatureKind::Mean);
    assert!((c.range[1] - 0.5 / R).abs() < 1e-9 / R && (c.range[0] + 0.5 / R).abs() < 1e-9 / R, "{:?}", c.range);
    scene.shading.analysis = None;
    assert_eq!(render(&ts, &scene, &cam, &settings, &|_, _| {}).pixels, images[0], "off again: the lit image");
}
