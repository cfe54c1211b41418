//! Every example scene in the repository's `scenes/` folder loads and renders a small image
//! with no NaN, infinite or negative value, and is not black.

use std::path::Path;

use renderer::material::bsdf::Bsdf;
use renderer::render::{RenderSettings, render, scene_camera};
use renderer::trace_scene::{GeometrySettings, TraceScene};

#[test]
fn every_example_scene_loads_and_renders() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("the scenes folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 2, "scenes: {files:?}");
    for f in &files {
        let loaded = import::load(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let s = loaded.scene;
        let ts = TraceScene::build(&s, &GeometrySettings::default());
        let rs = RenderSettings { width: 32, height: 24, samples_per_pixel: 1 };
        let film = render(&ts, &s, &scene_camera(&s), &rs, &|_, _| {});
        let bad = film.pixels.iter().filter(|p| !(p.is_finite() && p.min_element() >= 0.0)).count();
        assert_eq!(bad, 0, "{}: {bad} pixels are NaN, infinite or negative", f.display());
        assert!(film.pixels.iter().any(|p| p.max_element() > 0.05), "{}: the image is black", f.display());
    }
}

/// A white Lambertian floor under a point light of intensity `I` at height `h`: radiance
/// `I cos / r^2` (the lights' convention: no 1/pi), and zero where a square occludes it.
#[test]
fn point_lights_fall_off_with_the_square_of_the_distance_and_cast_shadows() {
    use renderer::glam::DVec3;
    use renderer::math::Ray;
    use renderer::scene::{Light, Material, Scene};
    let mut s = Scene {
        shading: renderer::scene::Shading { ambient: DVec3::ZERO, ..Default::default() },
        ..Default::default()
    };
    s.shading.materials[0] = Material { bsdf: Bsdf::lambert(DVec3::ONE), ..Material::default() };
    s.geometry_mut().triangles.extend(import::shapes::square(DVec3::ZERO, DVec3::Y, 20.0, 0));
    // A small square at height 1 over x = 4.
    s.geometry_mut().triangles.extend(import::shapes::square(DVec3::new(4.0, 1.0, 0.0), DVec3::Y, 0.5, 0));
    let (h, i) = (2.0, 8.0);
    let lights = [Light::Point { position: DVec3::new(0.0, h, 0.0), intensity: DVec3::splat(i) }];
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    let seen = |x: f64| {
        let target = DVec3::new(x, 0.0, 0.3);
        let eye = target + DVec3::new(0.1, 5.0, 0.2);
        renderer::shade::radiance(&ts, &s, &lights, &Ray::new(eye, target - eye), 1).x
    };
    for x in [0.0, 1.0, 2.5] {
        let d = DVec3::new(x, -h, 0.3);
        let want = i * (h / d.length()) / d.length_squared();
        assert!((seen(x) - want).abs() < 1e-9 * want, "x = {x}: {} against {want}", seen(x));
    }
    // Behind the small square, seen from the light: x = 8 at the floor (the square is at
    // x = 4, half way down).
    assert_eq!(seen(8.0), 0.0, "the square's shadow");
    assert!(seen(9.0) > 0.0, "lit past the shadow");
}

/// Values finite in f64 but not in the f32 the renderer keeps them in (1e300), negative
/// radiometric values and non-finite angles: each a clear error naming what, never an image
/// of inf or NaN pixels.
#[test]
fn scene_values_beyond_f32_or_physics_are_errors() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let teapot = root.join("data/models/teapot_newell_32patches_306verts.txt").display().to_string();
    let map = root.join("data/envmaps/studio_small_03_1k.hdr").display().to_string();
    let object = format!("[[object]]\nfile = \"{teapot}\"\n");
    let cases = [
        (format!("background = [1e300, 0, 0]\n{object}"), "the background"),
        (format!("ambient = -0.5\n{object}"), "`ambient` must be finite and not negative"),
        (format!("[[light]]\ndirection = [0, 1, 0]\nintensity = 1e300\n{object}"), "light 0's intensity"),
        (format!("[[material]]\nname = \"m\"\ndiffuse = [1e300, 0, 0]\n{object}material = \"m\"\n"), "diffuse"),
        (
            format!("[[material]]\nname = \"g\"\nkind = \"glass\"\ntint = [1e300, 1, 1]\n{object}material = \"g\"\n"),
            "material 1 (g)'s tint",
        ),
        (format!("[environment]\nfile = \"{map}\"\nintensity = 1e39\n{object}"), "`intensity` must be finite"),
        (format!("[environment]\nfile = \"{map}\"\nrotation = nan\n{object}"), "`rotation` must be finite"),
        (format!("[environment]\nfile = \"{map}\"\nrotation = inf\n{object}"), "`rotation` must be finite"),
    ];
    let dir = std::env::temp_dir().join(format!("freeform-scene-values-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    for (k, (text, want)) in cases.iter().enumerate() {
        let f = dir.join(format!("case{k}.toml"));
        std::fs::write(&f, text).expect("write scene");
        match import::load(&f) {
            Ok(_) => panic!("case {k} ({want}) loaded"),
            Err(e) => assert!(e.to_string().contains(want), "case {k}: {e}"),
        }
    }
}

/// Devices and special files are refused by name (`/dev/urandom` never ends, `/dev/zero`
/// fills memory); a converted model (`.ffmodel`) is an object like its IGES file.
#[test]
fn objects_are_regular_files_and_converted_models_are_objects() {
    let dir = std::env::temp_dir().join(format!("freeform-scene-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    for device in ["/dev/urandom", "/dev/zero", "/tmp"] {
        let f = dir.join("device.toml");
        std::fs::write(&f, format!("[[object]]\nfile = \"{device}.txt\"\n[[object]]\nfile = \"{device}\"\n"))
            .expect("write scene");
        let e = import::load(&f).map(|_| ()).expect_err("refused");
        let e = e.to_string();
        assert!(e.contains("cannot read object file") || e.contains("not a regular file"), "{device}: {e}");
    }
    for device in ["/dev/urandom", "/dev/zero"] {
        let f = dir.join("device.toml");
        std::fs::write(&f, format!("[[object]]\nfile = \"{device}\"\n")).expect("write scene");
        let e = import::load(&f).map(|_| ()).expect_err("refused").to_string();
        assert!(e.contains(&format!("{device}: not a regular file")), "{device}: {e}");
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let iges = import::load(&root.join("data/models/occ/knob.igs")).expect("the knob");
    let report = iges.report.clone().expect("a report");
    let key = import::cache::CacheKey::new(
        &std::fs::read(root.join("data/models/occ/knob.igs")).expect("read"),
        1e-4,
        import::iges::Conversion::Exact,
    );
    import::cache::write(&dir.join("knob.ffmodel"), &key, &iges.scene, &report, &[]).expect("write the model");
    let f = dir.join("model.toml");
    std::fs::write(&f, "[[object]]\nfile = \"knob.ffmodel\"\ntranslate = [1, 0, 0]\n").expect("write scene");
    let s = import::load(&f).expect("the converted model as an object").scene;
    assert_eq!(s.patches.len(), iges.scene.patches.len());
    assert_eq!(s.patch_trims.len(), iges.scene.patch_trims.len());
    let (a, b) = (s.patches[0].patch.eval(0.5, 0.5), iges.scene.patches[0].patch.eval(0.5, 0.5));
    assert!((a - b - glam::DVec3::X).length() < 1e-12, "moved by translate: {a} vs {b}");
}
