//! The path-traced integrator against analytic answers, through the whole pipeline (render
//! session, tiles, passes, film): a closed white room glowing from its own walls, the white
//! furnace with every energy-conserving shader, and the direct mode's answer where there is
//! no indirect light; and the same bits for any thread count (workers:
//! `workbench/tests/session.rs`).

use std::sync::Arc;
use std::time::Duration;

use glam::{DVec3, Vec3};
use renderer::camera::Camera;
use renderer::environment::EnvMap;
use renderer::integrator::Integrator;
use renderer::material::bsdf::Bsdf;
use renderer::scene::{Environment, Material, Scene, Shading};
use renderer::session::{FilmView, RenderSession, SessionConfig, SessionSettings};
use renderer::trace_scene::{GeometrySettings, TraceScene};

fn render(scene: Scene, cam: Camera, settings: SessionSettings, threads: usize) -> FilmView {
    let ts = Arc::new(TraceScene::build(&scene, &GeometrySettings::default()));
    let config = SessionConfig { local_threads: threads, ..SessionConfig::default() };
    let session = RenderSession::start(Arc::new(scene), ts, cam, settings, config).expect("a session");
    let v = session.wait_converged(Duration::from_secs(600)).expect("the frame converges");
    session.stop();
    v
}

fn path(w: u32, h: u32, spp: u32) -> SessionSettings {
    SessionSettings {
        samples_per_pass: spp.min(16),
        preview: false,
        integrator: Integrator::Path,
        ..SessionSettings::new(w, h, spp)
    }
}

fn mean(v: &FilmView) -> DVec3 {
    v.pixels.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / v.pixels.len() as f64
}

fn material(name: &str, bsdf: Bsdf) -> Material {
    Material { name: name.into(), bsdf, texture: None }
}

/// The six inner faces of the cube `[-1, 1]^3`, material 0.
fn closed_room() -> Scene {
    let mut s = Scene::new(Default::default(), Shading { background: DVec3::ZERO, ..Shading::default() });
    for n in [DVec3::X, DVec3::Y, DVec3::Z, -DVec3::X, -DVec3::Y, -DVec3::Z] {
        s.geometry_mut().triangles.extend(import::shapes::square(-n, n, 2.0, 0));
    }
    s
}

#[test]
fn a_closed_white_room_glows_at_its_emission_over_one_minus_its_albedo() {
    // Every wall Lambertian of albedo 0.8 and emitting L_e: L = L_e + 0.8 L everywhere, so
    // L = L_e / (1 - 0.8), whatever the view. Through the path integrator alone: emission found
    // by BSDF samples, Russian roulette ending the paths.
    let mut scene = closed_room();
    scene.shading.materials = vec![material("white", Bsdf::lambert(DVec3::splat(0.8)))];
    scene.shading.emission = vec![DVec3::new(0.5, 0.25, 1.0)];
    scene.shading.ambient = DVec3::splat(0.3); // the direct mode's stand-in: ignored here
    let cam = Camera::look_at(DVec3::new(0.1, -0.2, 0.3), DVec3::new(1.0, 0.7, -0.9), DVec3::Y, 70.0);
    let v = render(scene, cam, path(48, 32, 64), 2);
    let want = DVec3::new(0.5, 0.25, 1.0) / (1.0 - 0.8);
    let got = mean(&v);
    let err = ((got - want) / want).abs().max_element();
    eprintln!("white room: {got} against {want}, {:.3}% off", err * 100.0);
    assert!(err < 0.01, "the room shows {got}, the analytic radiance is {want} ({:.2}% off)", err * 100.0);
    // No pixel is far off either (64 paths each: about 11% standard deviation).
    let worst = v.pixels.iter().map(|p| ((p.as_dvec3() - want) / want).abs().max_element()).fold(0.0, f64::max);
    assert!(worst < 0.6, "a pixel {:.0}% off", worst * 100.0);
}

/// A uniform white sky of radiance 1.
fn white_sky() -> Environment {
    Environment::new(EnvMap::new(64, 32, vec![Vec3::ONE; 64 * 32]).expect("map"), 16)
}

#[test]
fn the_white_furnace_shows_nothing_with_energy_conserving_shaders() {
    // Objects of white Lambert, a lossless mirror, solid glass and a thin pane in a white
    // sky: light neither gained nor lost, so every pixel converges to the sky's radiance,
    // whatever the geometry (a closed patch blob, a mesh square, a cube). Environment light
    // samples, BSDF samples and their MIS weights all take part.
    let mut scene = Scene::new(Default::default(), Shading { background: DVec3::ZERO, ..Shading::default() });
    scene.shading.materials = vec![
        material("white", Bsdf::lambert(DVec3::ONE)),
        material("mirror", Bsdf::Mirror { tint: DVec3::ONE }),
        material("glass", Bsdf::Glass { ior: 1.5, tint: DVec3::ONE, thin: false }),
        material("pane", Bsdf::Glass { ior: 1.5, tint: DVec3::ONE, thin: true }),
    ];
    scene.shading.environment = Some(white_sky());
    // No lights but the sky (a scene without lights gets the default pair).
    scene.shading.lights = vec![renderer::scene::Light::Directional { towards: DVec3::Y, intensity: DVec3::ZERO }];
    let g = scene.geometry_mut();
    for p in freeform_tests::blob() {
        g.patches.push(renderer::scene::ScenePatch { patch: p.into(), material: 0 });
    }
    g.triangles.extend(import::shapes::square(DVec3::new(0.0, -1.2, 0.0), DVec3::Y, 6.0, 0));
    g.triangles.extend(import::shapes::square(DVec3::new(1.6, 0.0, 0.5), DVec3::new(-1.0, 0.2, 0.3), 1.5, 1));
    g.triangles.extend(import::shapes::square(DVec3::new(-1.5, 0.2, 0.8), DVec3::new(1.0, 0.0, 0.6), 1.2, 3));
    for n in [DVec3::X, DVec3::Y, DVec3::Z, -DVec3::X, -DVec3::Y, -DVec3::Z] {
        g.triangles.extend(import::shapes::square(DVec3::new(0.2, 0.9, 1.6) + n * 0.35, n, 0.7, 2));
    }
    let cam = Camera::look_at(DVec3::new(2.5, 2.0, 5.0), DVec3::new(0.0, 0.0, 0.3), DVec3::Y, 45.0);
    let v = render(scene, cam, path(48, 32, 64), 2);
    let got = mean(&v);
    eprintln!("furnace: {got}");
    assert!((got - DVec3::ONE).abs().max_element() < 0.01, "the furnace shows {got}");
    let worst = v.pixels.iter().map(|p| (p.as_dvec3() - DVec3::ONE).abs().max_element()).fold(0.0, f64::max);
    assert!(worst < 0.25, "a pixel {worst} off the sky's radiance");
}

/// A map with a small bright sun on a blue sky over a dark ground (the light-sampling case).
fn sunny_sky() -> Environment {
    let (w, h) = (128u32, 64u32);
    let texels = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            let (dx, dy) = (x - 40.0, y - 14.0);
            if dx * dx + dy * dy < 9.0 {
                Vec3::new(60.0, 50.0, 30.0)
            } else if y < h as f32 / 2.0 {
                Vec3::new(0.3, 0.45, 0.9)
            } else {
                Vec3::splat(0.05)
            }
        })
        .collect();
    Environment::new(EnvMap::new(w, h, texels).expect("map"), 64)
}

#[test]
fn where_light_does_not_bounce_the_path_mode_agrees_with_the_direct_mode() {
    // A plane seen from above under a sunny sky: one bounce is all the light there is, so both
    // integrators estimate the same integral, by different strategies (the direct mode's
    // light samples and specular continuations; the path mode's one light sample and one
    // BSDF sample, MIS-weighted). Phong, car paint and a mirror side by side.
    let mut scene = Scene::new(Default::default(), Shading { background: DVec3::ZERO, ..Shading::default() });
    scene.shading.ambient = DVec3::ZERO;
    scene.shading.materials = vec![
        material(
            "phong",
            Bsdf::Phong { diffuse: DVec3::new(0.6, 0.4, 0.3), specular: DVec3::splat(0.3), shininess: 30.0 },
        ),
        material(
            "paint",
            Bsdf::CarPaint {
                base: DVec3::new(0.5, 0.05, 0.05),
                flake: DVec3::splat(0.3),
                flake_shininess: 40.0,
                coat_ior: 1.5,
            },
        ),
        material("mirror", Bsdf::Mirror { tint: DVec3::splat(0.8) }),
    ];
    scene.shading.environment = Some(sunny_sky());
    for (k, x) in [-2.0, 0.0, 2.0].into_iter().enumerate() {
        scene.geometry_mut().triangles.extend(import::shapes::square(DVec3::new(x, 0.0, 0.0), DVec3::Y, 2.0, k as u32));
    }
    let cam = Camera::look_at(DVec3::new(0.0, 4.0, 4.0), DVec3::ZERO, DVec3::Y, 50.0);
    let (w, h) = (48, 24);
    let path_view = render(scene.clone(), cam, path(w, h, 256), 2);
    let direct = SessionSettings { samples_per_pass: 16, preview: false, ..SessionSettings::new(w, h, 64) };
    let direct_view = render(scene, cam, direct, 2);
    // Per third of the image (one material each), the means agree within 1.5%.
    for third in 0..3u32 {
        let pick = |v: &FilmView| {
            let px: Vec<DVec3> =
                (0..w * h).filter(|i| (i % w) * 3 / w == third).map(|i| v.pixels[i as usize].as_dvec3()).collect();
            px.iter().sum::<DVec3>() / px.len() as f64
        };
        let (p, d) = (pick(&path_view), pick(&direct_view));
        let err = ((p - d).abs() / d.max(DVec3::splat(1e-3))).max_element();
        eprintln!("third {third}: path {p}, direct {d}, {:.2}% apart", err * 100.0);
        assert!(err < 0.015, "third {third}: path {p} against direct {d} ({:.2}% off)", err * 100.0);
    }
}

#[test]
fn path_traced_frames_are_bit_identical_for_any_thread_count() {
    let mut scene = closed_room();
    scene.shading.materials = vec![material(
        "white",
        Bsdf::Phong { diffuse: DVec3::splat(0.7), specular: DVec3::splat(0.2), shininess: 20.0 },
    )];
    scene.shading.emission = vec![DVec3::splat(0.3)];
    scene.shading.lights =
        vec![renderer::scene::Light::Point { position: DVec3::new(0.3, 0.8, 0.2), intensity: DVec3::ONE }];
    let cam = Camera::look_at(DVec3::new(0.1, -0.2, 0.3), DVec3::new(1.0, 0.7, -0.9), DVec3::Y, 70.0);
    let settings = SessionSettings { samples_per_pass: 2, ..path(40, 24, 8) };
    let a = render(scene.clone(), cam, settings, 1);
    let b = render(scene.clone(), cam, settings, 2);
    let c = render(scene, cam, settings, 3);
    assert_eq!(a.samples_per_pixel, 8);
    let bits = |v: &FilmView| v.pixels.iter().flat_map(|p| p.to_array().map(f32::to_bits)).collect::<Vec<_>>();
    assert!(bits(&a) == bits(&b) && bits(&b) == bits(&c), "the frames differ");
    assert!(a.pixels.iter().all(|p| p.is_finite() && p.min_element() > 0.0));
}

#[test]
fn a_shadow_catcher_shows_its_backdrop_in_the_path_mode_too() {
    // Unshadowed, a shadow catcher is exactly the backdrop; the path mode shades it as the
    // direct mode defines it (not black, as a shader without lobes would be).
    let mut scene = Scene::new(Default::default(), Shading { background: DVec3::ZERO, ..Shading::default() });
    scene.shading.materials = vec![material("catcher", Bsdf::ShadowCatcher { shadow: 1.0, reflection: 0.0 })];
    scene.shading.environment = Some(white_sky());
    scene.shading.lights = vec![renderer::scene::Light::Directional { towards: DVec3::Y, intensity: DVec3::ZERO }];
    scene.geometry_mut().triangles.extend(import::shapes::square(DVec3::ZERO, DVec3::Y, 40.0, 0));
    let cam = Camera::look_at(DVec3::new(0.0, 2.0, 5.0), DVec3::ZERO, DVec3::Y, 45.0);
    let v = render(scene, cam, path(32, 24, 4), 2);
    assert!(v.pixels.iter().all(|p| (p.as_dvec3() - DVec3::ONE).abs().max_element() < 1e-4), "{:?}", &v.pixels[..4]);
}
