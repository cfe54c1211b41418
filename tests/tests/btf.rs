//! BTF materials through the whole pipeline: scene file, wire encoding for workers, and
//! shading under environment light samples and point lights.

use std::path::Path;

use freeform_tests::{flat_grid, scene_of};
use glam::{DVec3, Vec3};
use renderer::codec::{decode_scene, encode_scene};
use renderer::environment::EnvMap;
use renderer::material::bsdf::Bsdf;
use renderer::material::btf::surface::BtfMapping;
use renderer::material::btf::{CompressSettings, MaterialKind, Scheme, generate};
use renderer::math::Ray;
use renderer::scene::{Environment, Light, Scene};
use renderer::shade::radiance;
use renderer::trace_scene::{GeometrySettings, TraceScene};

fn flat_btf_scene(scheme: Scheme) -> Scene {
    let mut scene = scene_of(&flat_grid(2));
    let settings = CompressSettings { clusters: 1, components: 2, iterations: 1, reassign: 1 };
    scene.shading.btfs = vec![std::sync::Arc::new(generate(MaterialKind::Flat, 2, &settings))];
    scene.shading.materials[0].bsdf = Bsdf::Btf { btf: 0, mapping: BtfMapping { scale: 3.0, rotation: 0.4, scheme } };
    scene.shading.ambient = DVec3::ZERO;
    scene
}

#[test]
fn a_flat_lambertian_btf_in_a_white_sky_shows_its_albedo() {
    for scheme in Scheme::ALL {
        let mut scene = flat_btf_scene(scheme);
        let map = EnvMap::new(64, 32, vec![Vec3::ONE; 64 * 32]).expect("map");
        scene.shading.environment = Some(Environment::new(map, 256));
        let ts = TraceScene::build(&scene, &GeometrySettings::default());
        let mut worst: f64 = 0.0;
        for k in 0..60u64 {
            let target = DVec3::new(0.3 + 0.02 * k as f64, 0.4 + 0.015 * k as f64, 0.0);
            let ray = Ray::new(target + DVec3::new(0.3, -0.2, 1.0), DVec3::new(-0.3, 0.2, -1.0));
            let l = radiance(&ts, &scene, &[], &ray, k + 1);
            worst = worst.max(((l - MaterialKind::FLAT_ALBEDO) / MaterialKind::FLAT_ALBEDO).abs().max_element());
        }
        // Nearest is piecewise constant in theta, so it is far off; the others follow cos.
        let tolerance = if scheme == Scheme::Nearest { 0.12 } else { 0.04 };
        assert!(worst < tolerance, "{scheme:?}: radiance differs from the albedo by {worst}");
    }
}

#[test]
fn a_point_light_on_a_flat_btf_matches_lambert() {
    let scene = flat_btf_scene(Scheme::Quadrilinear);
    let ts = TraceScene::build(&scene, &GeometrySettings::default());
    let light = Light::Point { position: DVec3::new(1.0, 1.0, 3.0), intensity: DVec3::splat(9.0) };
    for target in [DVec3::new(0.5, 0.5, 0.0), DVec3::new(1.5, 0.8, 0.0), DVec3::new(1.0, 1.9, 0.0)] {
        let ray = Ray::new(target + DVec3::new(0.0, -1.0, 2.0), DVec3::new(0.0, 1.0, -2.0));
        let l = radiance(&ts, &scene, std::slice::from_ref(&light), &ray, 1);
        let d = DVec3::new(1.0, 1.0, 3.0) - target;
        // The lights' convention: a white Lambertian facing a unit light reads 1.
        let want = MaterialKind::FLAT_ALBEDO * 9.0 * d.normalize().z / d.length_squared();
        assert!(((l - want) / want).abs().max_element() < 0.02, "at {target}: {l} vs {want}");
    }
}

#[test]
fn scene_files_name_generated_btfs_and_workers_receive_them() {
    let text = r#"
        [[material]]
        name = "seat"
        kind = "btf"
        btf = "flat"
        btf_size = 2
        btf_scale = 6
        btf_rotation = 90
        btf_scheme = "barycentric"
        [[material]]
        name = "trim"
        kind = "btf"
        btf = "flat"
        btf_size = 2
        [[object]]
        plane = { center = [0, 0, 0], normal = [0, 0, 1], size = 2 }
        material = "seat"
    "#;
    let mut scene = import::scene_file::parse_scene(text, Path::new("/tmp/x.toml")).expect("parses").scene;
    // One BTF for both materials (same source and size).
    assert_eq!(scene.shading.btfs.len(), 1);
    let Bsdf::Btf { btf: 0, mapping } = scene.shading.materials[1].bsdf else {
        panic!("{:?}", scene.shading.materials[1])
    };
    assert_eq!(mapping.scheme, Scheme::Barycentric);
    assert!((mapping.scale - 6.0).abs() < 1e-12 && (mapping.rotation - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert!(matches!(scene.shading.materials[2].bsdf, Bsdf::Btf { btf: 0, .. }));
    // Workers get what they render (names of parts stay with the workbench).
    scene.geometry_mut().parts.clear();
    let back = decode_scene(&encode_scene(&scene)).expect("decodes");
    assert!(back == scene, "the scene changed on the wire");
}

#[test]
fn a_missing_or_broken_btf_file_is_an_error_naming_file_and_line() {
    let dir = std::env::temp_dir().join(format!("freeform-btf-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(dir.join("broken.btf"), b"FFBTF\x1a\n\0\x02\0\0\0").expect("write");
    for (file, says) in [("missing.btf", "missing.btf"), ("broken.btf", "truncated")] {
        let text = format!(
            "[[material]]\nname = \"m\"\nkind = \"btf\"\nbtf = \"{file}\"\n[[object]]\nplane = {{ size = 1 }}\nmaterial = \"m\"\n"
        );
        let e = import::scene_file::parse_scene(&text, &dir.join("s.toml")).expect_err("fails").to_string();
        assert!(e.contains("s.toml") && e.contains(":4") && e.contains(says), "{e}");
    }
    let e = import::scene_file::parse_scene("[[material]]\nname = \"m\"\nkind = \"btf\"\n", &dir.join("s.toml"))
        .expect_err("fails")
        .to_string();
    assert!(e.contains("needs `btf"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn generated_btfs_are_cached_and_a_damaged_cache_is_made_again() {
    let dir = std::env::temp_dir().join(format!("freeform-btf-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let settings = CompressSettings { clusters: 2, components: 2, iterations: 2, reassign: 1 };
    let mut notes = Vec::new();
    let made = import::cache::generated_btf(Some(&dir), MaterialKind::Plastic, 3, &settings, &mut notes);
    assert!(notes.is_empty(), "{notes:?}");
    let files: Vec<_> = std::fs::read_dir(&dir).expect("the cache folder").flatten().map(|e| e.path()).collect();
    assert_eq!(files.len(), 1, "{files:?}");
    // From the cache: the same BTF.
    let again = import::cache::generated_btf(Some(&dir), MaterialKind::Plastic, 3, &settings, &mut notes);
    assert!(again == made && notes.is_empty(), "{notes:?}");
    // Another size is another entry.
    let other = import::cache::generated_btf(Some(&dir), MaterialKind::Plastic, 2, &settings, &mut notes);
    assert_eq!((other.width, std::fs::read_dir(&dir).expect("folder").count()), (2, 2));
    // A damaged file: noted, made again, and the cache repaired.
    let bytes = std::fs::read(&files[0]).expect("cache file");
    std::fs::write(&files[0], &bytes[..bytes.len() / 2]).expect("damage");
    let repaired = import::cache::generated_btf(Some(&dir), MaterialKind::Plastic, 3, &settings, &mut notes);
    assert!(repaired == made, "made again differently");
    assert!(notes.len() == 1 && notes[0].contains("truncated") && notes[0].contains("generated again"), "{notes:?}");
    assert_eq!(std::fs::read(&files[0]).expect("cache file"), bytes);
    let _ = std::fs::remove_dir_all(&dir);
}
