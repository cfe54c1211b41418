//! HDR environment lighting and the paper's shaders through the whole pipeline: scene file,
//! wire encoding for workers, and shading.

use std::path::Path;

use freeform_tests::{flat_grid, scene_of};
use glam::{DVec3, Vec3};
use renderer::codec::{decode_scene, encode_scene};
use renderer::environment::EnvMap;
use renderer::material::bsdf::Bsdf;
use renderer::math::Ray;
use renderer::render::{RenderSettings, render, scene_camera};
use renderer::scene::{Environment, Material};
use renderer::shade::radiance;
use renderer::trace_scene::{GeometrySettings, TraceScene};

fn paint_scene() -> renderer::scene::Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/scenes/teapot_car_paint.toml");
    import::load(&p).expect("the car paint scene loads").scene
}

#[test]
fn the_scene_file_names_shaders_and_an_environment() {
    let s = paint_scene();
    let env = s.shading.environment.as_ref().expect("an environment");
    assert_eq!((env.map.width, env.map.height, env.samples), (1024, 512, 16));
    assert!((env.map.rotation - 30f64.to_radians()).abs() < 1e-12);
    let kinds: Vec<_> = s.shading.materials.iter().map(|m| m.bsdf).collect();
    assert!(kinds.iter().any(|k| matches!(k, Bsdf::CarPaint { coat_ior, .. } if *coat_ior == 1.5)));
    assert!(kinds.iter().any(|k| matches!(k, Bsdf::Glass { thin: false, .. })));
}

#[test]
fn shaders_and_environment_survive_the_wire() {
    let s = paint_scene();
    let back = decode_scene(&encode_scene(&s)).expect("decodes");
    assert_eq!(back, s);
}

/// White Lambertian patches under a uniform white sky of 256 light samples, no other light.
fn furnace(patches: &[renderer::geometry::bezier_patch::BezierPatch]) -> (renderer::scene::Scene, TraceScene) {
    let mut scene = scene_of(patches);
    scene.shading.materials[0] = Material { bsdf: Bsdf::lambert(DVec3::ONE), ..Material::default() };
    scene.shading.ambient = DVec3::ZERO;
    let map = EnvMap::new(64, 32, vec![Vec3::ONE; 64 * 32]).expect("map");
    scene.shading.environment = Some(Environment::new(map, 256));
    let ts = TraceScene::build(&scene, &GeometrySettings::default());
    (scene, ts)
}

#[test]
fn a_white_diffuse_object_in_a_white_sky_shows_its_albedo() {
    // The furnace test: L = 1 everywhere, a flat white Lambertian (nothing occludes its
    // upper hemisphere), no other light.
    let (scene, ts) = furnace(&flat_grid(2));
    let mut worst: f64 = 0.0;
    for k in 0..200u64 {
        let target = DVec3::new(
            0.2 + 1.6 * ((k as f64 * 0.37).sin() * 0.5 + 0.5),
            0.2 + 1.6 * ((k as f64 * 0.91).cos() * 0.5 + 0.5),
            0.0,
        );
        let ray = Ray::new(target + DVec3::new(0.3, -0.2, 1.0), DVec3::new(-0.3, 0.2, -1.0));
        let l = radiance(&ts, &scene, &[], &ray, k + 1);
        worst = worst.max((l - DVec3::ONE).abs().max_element());
    }
    assert!(worst < 0.03, "furnace: radiance differs from the albedo by {worst}");
}

#[test]
fn no_nan_or_infinity_reaches_the_film() {
    let s = paint_scene();
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    let film =
        render(&ts, &s, &scene_camera(&s), &RenderSettings { width: 24, height: 18, samples_per_pixel: 1 }, &|_, _| {});
    assert!(film.pixels.iter().all(|p| p.is_finite() && p.min_element() >= 0.0));
    assert!(film.pixels.iter().any(|p| p.max_element() > 0.05), "the image is black");
}

#[test]
fn a_white_diffuse_convex_solid_in_a_white_sky_shows_its_albedo() {
    // The same on the closed blob, whose faces meet at creases: shadow rays from the creases
    // must not see the neighbouring patch.
    let (scene, ts) = furnace(&freeform_tests::blob());
    let mut worst: f64 = 0.0;
    for k in 0..400u64 {
        let d = DVec3::new((k as f64 * 0.37).sin(), (k as f64 * 0.91).cos(), 0.3 * (k as f64 * 0.13).sin()).normalize();
        let ray = Ray::new(d * 4.0, -d + DVec3::splat(0.01));
        worst = worst.max((radiance(&ts, &scene, &[], &ray, k + 1) - DVec3::ONE).abs().max_element());
    }
    assert!(worst < 0.03, "furnace: radiance differs from the albedo by {worst}");
}

#[test]
fn an_iges_model_in_a_scene_file_takes_its_material_and_the_map() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/scenes/sunglasses_glass.toml");
    let s = import::load(&p).expect("the sunglasses scene loads").scene;
    assert_eq!(s.patches.len(), 1521);
    let lens = s.patches[0].material as usize;
    assert!(matches!(s.shading.materials[lens].bsdf, Bsdf::Glass { thin: true, .. }));
    assert!(s.patches.iter().all(|q| q.material as usize == lens));
    let env = s.shading.environment.as_ref().expect("the EXR map");
    assert_eq!((env.map.width, env.map.height), (1024, 512));
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    let film =
        render(&ts, &s, &scene_camera(&s), &RenderSettings { width: 16, height: 12, samples_per_pixel: 1 }, &|_, _| {});
    assert!(film.pixels.iter().all(|p| p.is_finite()));
}
