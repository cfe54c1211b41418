//! Interleaved sampling and the discontinuity buffer (paper section 4.2) through the render
//! session: the filter lowers the error of a few samples, keeps edges, and accumulated frames
//! converge to the unfiltered many-sample reference.

use std::sync::Arc;
use std::time::Duration;

use glam::{DVec3, Vec3};
use renderer::camera::Camera;
use renderer::environment::EnvMap;
use renderer::material::bsdf::Bsdf;
use renderer::scene::{Environment, Material, Scene};
use renderer::session::{FilmView, RenderSession, SessionConfig, SessionSettings};
use renderer::trace_scene::{GeometrySettings, TraceScene};

/// A white floor and a red square floating over it, under a sky with a small bright sun:
/// the square casts a soft shadow whose penumbra the light samples must resolve.
fn scene() -> (Arc<Scene>, Arc<TraceScene>, Camera) {
    let mut s = Scene {
        shading: renderer::scene::Shading {
            materials: vec![
                Material { name: "floor".into(), bsdf: Bsdf::lambert(DVec3::splat(0.7)), texture: None },
                // A highlight peak of 0.6: the image this test was written with (specular 0.1
                // in the normalised lobe, times (40 + 8) / 8).
                Material {
                    name: "red".into(),
                    bsdf: Bsdf::Phong {
                        diffuse: DVec3::new(0.7, 0.1, 0.1),
                        specular: DVec3::splat(0.6),
                        shininess: 40.0,
                    },
                    texture: None,
                },
            ],
            ambient: DVec3::ZERO,
            ..Default::default()
        },
        ..Default::default()
    };
    s.geometry_mut().triangles.extend(import::shapes::square(DVec3::ZERO, DVec3::Y, 8.0, 0));
    s.geometry_mut().triangles.extend(import::shapes::square(
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.2, 1.0, 0.1),
        1.6,
        1,
    ));
    let (w, h) = (64u32, 32u32);
    let texels = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            let (dx, dy) = (x - 20.0, y - 8.0);
            if dx * dx + dy * dy < 6.0 {
                Vec3::new(40.0, 36.0, 30.0)
            } else if y < h as f32 / 2.0 {
                Vec3::new(0.4, 0.5, 0.8)
            } else {
                Vec3::splat(0.1)
            }
        })
        .collect();
    s.shading.environment = Some(Environment::new(EnvMap::new(w, h, texels).expect("map"), 4));
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    let cam = Camera::look_at(DVec3::new(0.0, 4.0, 5.0), DVec3::new(0.0, 0.3, 0.0), DVec3::Y, 45.0);
    (Arc::new(s), Arc::new(ts), cam)
}

fn render(spp: u32, interleave: u32) -> FilmView {
    render_with(spp, interleave, 1)
}

fn render_with(spp: u32, interleave: u32, edge_rays: u32) -> FilmView {
    let (s, ts, cam) = scene();
    let settings = SessionSettings { preview: false, interleave, edge_rays, ..SessionSettings::new(48, 36, spp) };
    let settings = SessionSettings { samples_per_pass: spp.min(16), ..settings };
    let session = RenderSession::start(s, ts, cam, settings, SessionConfig::default()).expect("start");
    let v = session.wait_converged(Duration::from_secs(300)).expect("converges");
    session.stop();
    v
}

fn rmse(a: &FilmView, b: &FilmView) -> f64 {
    let s: f64 = a.pixels.iter().zip(&b.pixels).map(|(p, q)| (*p - *q).as_dvec3().length_squared() / 3.0).sum();
    (s / a.pixels.len() as f64).sqrt()
}

#[test]
fn filtered_frames_converge_to_the_unfiltered_reference() {
    let reference = render(1024, 0);
    assert!(reference.pixels.iter().all(|p| p.is_finite()));
    let plain4 = rmse(&render(4, 0), &reference);
    let filtered4 = rmse(&render(4, 3), &reference);
    let filtered4_5 = rmse(&render(4, 5), &reference);
    // 9 and 25 pixels share their light samples: far less noise than 4 samples alone.
    assert!(filtered4 < 0.7 * plain4, "3x3: {filtered4} against {plain4} unfiltered");
    assert!(filtered4_5 < 0.7 * plain4, "5x5: {filtered4_5} against {plain4} unfiltered");
    // Accumulating fresh light samples frame after frame, the filter fades and the image
    // converges to the unfiltered reference: at 256 samples within 0.0165 RMSE (measured
    // 0.0149; 256 unfiltered samples: 0.0134; the 1024-sample reference's own noise is about
    // 0.006).
    let plain256 = rmse(&render(256, 0), &reference);
    let filtered256 = rmse(&render(256, 3), &reference);
    assert!(filtered256 < 0.0165, "3x3 at 256 spp: RMSE {filtered256} (unfiltered {plain256})");
    assert!(filtered256 < 1.25 * plain256, "3x3 at 256 spp: RMSE {filtered256} against {plain256} unfiltered");
}

#[test]
fn the_filter_does_not_blur_across_materials() {
    // At the red square's edge against the floor, the filtered image keeps the colours apart:
    // no floor pixel turns red.
    let (reference, filtered) = (render(256, 0), render(2, 5));
    let red = |p: &Vec3| p.x > 2.0 * p.y + 0.05;
    let aux_ok = filtered.aux.iter().zip(&filtered.pixels).all(|(a, p)| a.material != 0 || !red(p));
    assert!(aux_ok, "a floor pixel turned red");
    let count = |v: &FilmView| v.pixels.iter().filter(|p| red(p)).count();
    let (want, got) = (count(&reference), count(&filtered));
    assert!(want > 20 && got.abs_diff(want) <= 4, "red pixels: {got} filtered, {want} in the reference");
}

#[test]
fn silhouettes_get_no_halo_from_the_filter() {
    // A white square lit by the bright upper half of the map, seen from above against the
    // black lower half: its irradiance is the same everywhere, so a pixel that the square
    // covers in part is, in expectation, its cover times the inside's radiance. The filter
    // pools light per sample on the square, not per pixel, so the edge pixels keep that
    // expectation (pooling per pixel lends them their neighbours' full cover: +7% of the
    // inside's value on average over the edge here, measured).
    let white = Material { name: "white".into(), bsdf: Bsdf::lambert(DVec3::splat(0.8)), texture: None };
    let mut s = Scene {
        shading: renderer::scene::Shading { materials: vec![white], ambient: DVec3::ZERO, ..Default::default() },
        ..Default::default()
    };
    s.geometry_mut().triangles.extend(import::shapes::square(DVec3::ZERO, DVec3::Y, 2.0, 0));
    let (w, h) = (32u32, 16u32);
    let texels = (0..w * h).map(|i| if i / w < h / 2 { Vec3::ONE } else { Vec3::ZERO }).collect();
    s.shading.environment = Some(Environment::new(EnvMap::new(w, h, texels).expect("map"), 4));
    let ts = Arc::new(TraceScene::build(&s, &GeometrySettings::default()));
    // The camera turned about its axis, so that the edges cross the pixels at all covers.
    let cam = Camera::look_at(DVec3::new(0.0, 5.0, 0.0), DVec3::ZERO, DVec3::new(0.45, 0.0, 1.0), 30.0);
    let s = Arc::new(s);
    let frame = |spp: u32, interleave: u32| {
        let settings = SessionSettings { preview: false, interleave, ..SessionSettings::new(40, 40, spp) };
        let settings = SessionSettings { samples_per_pass: spp.min(16), ..settings };
        let session =
            RenderSession::start(s.clone(), ts.clone(), cam, settings, SessionConfig::default()).expect("start");
        let v = session.wait_converged(Duration::from_secs(300)).expect("converges");
        session.stop();
        v
    };
    let reference = frame(256, 0);
    let inside = reference.pixels[20 * 40 + 20].x;
    assert!(inside > 0.3, "the square's inside: {inside}");
    let edge: Vec<usize> = (0..reference.pixels.len())
        .filter(|&i| (0.1 * inside..0.9 * inside).contains(&reference.pixels[i].x))
        .collect();
    assert!(edge.len() > 40, "{} edge pixels", edge.len());
    for interleave in [3, 5] {
        let v = frame(4, interleave);
        let bias = edge.iter().map(|&i| v.pixels[i].x - reference.pixels[i].x).sum::<f32>() / edge.len() as f32;
        assert!(
            bias.abs() < 0.03 * inside,
            "{interleave}x{interleave}: mean error {bias} on the edge, inside {inside}"
        );
    }
}

#[test]
fn extra_rays_at_discontinuities_lower_their_error_and_converge() {
    // The square's silhouette and its shadow's edge on the floor: at 4 samples, 4 rays a
    // sample on the pixels where the discontinuity buffer's test fails (a 16-point
    // stratified pattern there instead of 4) lower the error on those pixels, and with many
    // samples the image still converges to the unfiltered reference.
    let reference = render(512, 0);
    let (w, h) = (reference.width, reference.height);
    let edges: Vec<usize> = (0..w * h)
        .filter(|i| renderer::interleave::on_discontinuity(&reference.aux, w, h, i % w, i / w))
        .map(|i| i as usize)
        .collect();
    assert!(edges.len() > 60 && edges.len() < (w * h / 3) as usize, "{} discontinuity pixels", edges.len());
    let on_edges = |v: &FilmView| {
        let s: f64 = edges.iter().map(|&i| (v.pixels[i] - reference.pixels[i]).as_dvec3().length_squared() / 3.0).sum();
        (s / edges.len() as f64).sqrt()
    };
    let (plain, edged) = (on_edges(&render_with(4, 3, 1)), on_edges(&render_with(4, 3, 4)));
    assert!(edged < 0.8 * plain, "on the edges: {edged} with 4 rays a sample, {plain} with one");
    let converged = rmse(&render_with(128, 3, 4), &reference);
    let unfiltered = rmse(&render(128, 0), &reference);
    assert!(
        converged < 1.25 * unfiltered,
        "128 spp: {converged} with the filter and edge rays, {unfiltered} unfiltered"
    );
}
