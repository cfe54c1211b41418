//! The shadow-catcher ground (`kind = "shadow_catcher"`): the backdrop exactly where nothing
//! shadows it (so its edge never shows), darker where an object hides the light, and a scene
//! file's parameters checked.

use freeform_tests::{blob, flat_grid};
use glam::{DVec3, Vec3};
use renderer::environment::EnvMap;
use renderer::material::bsdf::Bsdf;
use renderer::math::Ray;
use renderer::scene::{Environment, Geometry, Light, Material, Scene, ScenePatch};
use renderer::shade::radiance;
use renderer::trace_scene::{GeometrySettings, TraceScene};

/// A ground of 4 x 4 patches over `[0, 400]^2` (z = 0) in material 0, the blob (radius 1)
/// floating over its middle in material 1, a sky brighter towards +z than below and a
/// light straight above.
fn scene(catcher: Bsdf) -> (Scene, TraceScene) {
    let mut patches = Vec::new();
    for mut p in flat_grid(4) {
        for c in &mut p.cp {
            *c *= 100.0;
        }
        patches.push(ScenePatch { patch: p.into(), material: 0 });
    }
    for mut p in blob() {
        for c in &mut p.cp {
            *c += DVec3::new(200.0, 200.0, 1.6);
        }
        patches.push(ScenePatch { patch: p.into(), material: 1 });
    }
    let mut scene = Scene::from(Geometry { patches, ..Default::default() });
    scene.shading.materials = vec![
        Material { name: "ground".into(), bsdf: catcher, texture: None },
        Material { name: "blob".into(), bsdf: Bsdf::lambert(DVec3::splat(0.5)), texture: None },
    ];
    scene.shading.ambient = DVec3::ZERO;
    let (w, h) = (64, 32);
    let texels = (0..w * h)
        .map(|i| {
            let row = (i / w) as f32 / h as f32;
            Vec3::new(0.2 + row, 0.5, 1.2 - row) * (1.0 + 0.1 * ((i % w) as f32 * 0.3).sin())
        })
        .collect();
    scene.shading.environment = Some(Environment::new(EnvMap::new(w, h, texels).expect("map"), 64));
    scene.shading.lights = vec![Light::Directional { towards: DVec3::Z, intensity: DVec3::splat(2.0) }];
    let ts = TraceScene::build(&scene, &GeometrySettings::default());
    (scene, ts)
}

fn backdrop(scene: &Scene, dir: DVec3) -> DVec3 {
    scene.shading.environment.as_ref().expect("map").map.radiance_filtered(dir).as_dvec3()
}

/// A low camera ray through the ground point `(x, y, 0)` (passing below the blob's side
/// when aimed under it).
fn ray_to(x: f64, y: f64) -> Ray {
    let target = DVec3::new(x, y, 0.0);
    let dir = DVec3::new(-1.0, 0.3, -0.35).normalize();
    Ray::new(target - dir * 6.0, dir)
}

#[test]
fn the_ground_is_the_backdrop_where_nothing_shadows_it() {
    let (scene, ts) = scene(Bsdf::ShadowCatcher { shadow: 1.0, reflection: 0.0 });
    // Near the ground's corners, where the blob hides (almost) none of the sky, and just past
    // its edge: the same radiance as the map behind, so the edge cannot show.
    let points = [(1.0, 1.0), (399.0, 1.5), (2.0, 398.5), (399.5, 399.0), (400.5, 200.0), (-0.5, 100.0)];
    for (k, (x, y)) in points.iter().enumerate() {
        let ray = ray_to(*x, *y);
        let l = radiance(&ts, &scene, &scene.shading.lights, &ray, k as u64 + 1);
        let want = backdrop(&scene, ray.dir.normalize());
        assert!((l - want).abs().max_element() <= 1e-6 * want.max_element(), "at ({x}, {y}): {l} against {want}");
    }
}

#[test]
fn the_blob_darkens_the_ground_below_it() {
    let (scene, ts) = scene(Bsdf::ShadowCatcher { shadow: 1.0, reflection: 0.0 });
    let ray = ray_to(200.0, 200.0);
    let hit = ts.intersect(&ray).expect("the ray meets the ground");
    assert!(hit.point.z.abs() < 1e-9, "the ray passes below the blob: {}", hit.point);
    let want = backdrop(&scene, ray.dir.normalize());
    // Averaged over light sample sets: the overhead light is hidden, and much of the sky.
    let n = 32;
    let l = (0..n).map(|k| radiance(&ts, &scene, &scene.shading.lights, &ray, k + 1)).sum::<DVec3>() / n as f64;
    assert!(l.max_element() < 0.6 * want.max_element(), "under the blob: {l}, the backdrop {want}");
    assert!(l.min_element() > 0.0, "the sky around the blob still lights it: {l}");
    // Half the shadow: halfway between.
    let (half, ts) = self::scene(Bsdf::ShadowCatcher { shadow: 0.5, reflection: 0.0 });
    let h = (0..n).map(|k| radiance(&ts, &half, &half.shading.lights, &ray, k + 1)).sum::<DVec3>() / n as f64;
    assert!(((h - (want + l) * 0.5).abs().max_element()) < 1e-9 * want.max_element(), "{h} against {want} and {l}");
    // No shadow at all: the backdrop under the blob too.
    let (none, ts) = self::scene(Bsdf::ShadowCatcher { shadow: 0.0, reflection: 0.0 });
    let z = radiance(&ts, &none, &none.shading.lights, &ray, 7);
    assert!((z - want).abs().max_element() <= 1e-6 * want.max_element());
}

#[test]
fn a_reflecting_catcher_shows_the_object_and_leaves_the_rest_alone() {
    let (scene, ts) = scene(Bsdf::ShadowCatcher { shadow: 0.0, reflection: 1.0 });
    // A low ray that sees the blob mirrored in the ground near its foot...
    let target = DVec3::new(200.0, 196.0, 0.0);
    let dir = DVec3::new(0.0, 4.0, -1.6).normalize();
    let mirrored = Ray::new(target - dir * 4.0, dir);
    let r = reflect(dir);
    let via = TraceScene::intersect(&ts, &Ray::new(target + r * 1e-6, r));
    assert!(via.is_some(), "the test ray's mirror image meets the blob");
    let l = radiance(&ts, &scene, &scene.shading.lights, &mirrored, 3);
    let want = backdrop(&scene, dir);
    assert!((l - want).abs().max_element() > 1e-3, "the reflection changes the ground: {l} {want}");
    // ... and one whose mirror image misses everything: the backdrop exactly.
    let ray = ray_to(2.0, 2.0);
    let l = radiance(&ts, &scene, &scene.shading.lights, &ray, 3);
    let want = backdrop(&scene, ray.dir.normalize());
    assert!((l - want).abs().max_element() <= 1e-6 * want.max_element());
}

fn reflect(d: DVec3) -> DVec3 {
    DVec3::new(d.x, d.y, -d.z)
}

#[test]
fn scene_files_name_the_shadow_catcher_and_check_its_parameters() {
    let dir = std::env::temp_dir().join(format!("ff-catcher-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let write = |text: &str| {
        let p = dir.join("s.toml");
        std::fs::write(&p, text).expect("write");
        import::load(&p)
    };
    let base =
        "[[object]]\nplane = { size = 10 }\nmaterial = \"g\"\n[[material]]\nname = \"g\"\nkind = \"shadow_catcher\"\n";
    let s = write(&format!("{base}shadow = 0.7\nreflection = 0.1\n")).expect("loads").scene;
    let m = s.shading.materials.iter().find(|m| m.name == "g").expect("the material");
    assert_eq!(m.bsdf, Bsdf::ShadowCatcher { shadow: 0.7, reflection: 0.1 });
    let s = write(base).expect("loads").scene;
    let m = s.shading.materials.iter().find(|m| m.name == "g").expect("the material");
    assert_eq!(m.bsdf, Bsdf::ShadowCatcher { shadow: 1.0, reflection: 0.0 });
    let e = write(&format!("{base}shadow = 1.5\n")).err().expect("shadow 1.5 is refused");
    assert!(e.to_string().contains("`shadow` must be between 0 and 1"), "{e}");
}
