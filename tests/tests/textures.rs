//! Textured Phong: PNG textures on patches (their own `(u, v)`) and meshes (OBJ `vt`, the
//! plane's corners), scale, an unreadable file as a warning with the plain colour, and the
//! discontinuity buffer smoothing light but never the texture.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use renderer::render::{RenderSettings, render, scene_camera};
use renderer::session::{FilmView, RenderSession, SessionConfig, SessionSettings};
use renderer::trace_scene::{GeometrySettings, TraceScene};

/// A fresh folder with a red/white checker PNG of 2 x 2 squares of 8 x 8 texels in it (flat
/// squares: bilinear filtering blends only along their edges).
fn folder(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("freeform-textures-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let img = image::RgbImage::from_fn(16, 16, |x, y| {
        if (x / 8 + y / 8) % 2 == 0 { image::Rgb([255, 0, 0]) } else { image::Rgb([255, 255, 255]) }
    });
    img.save(dir.join("checker.png")).expect("save");
    dir
}

fn scene_file(dir: &Path, texture: &str, extra: &str) -> PathBuf {
    let text = format!(
        r#"
ambient = 0
[camera]
eye = [0, 6, 0]
up = [0, 0, -1]
target = [0, 0, 0]
fov = 40
{extra}
[[material]]
name = "checker"
diffuse = 1
specular = 0
texture = "{texture}"
texture_scale = 2
[[object]]
plane = {{ center = [0, 0, 0], normal = [0, 1, 0], size = 4 }}
material = "checker"
"#
    );
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).expect("write scene");
    p
}

const LIGHT: &str = "[[light]]\nkind = \"directional\"\ndirection = [0, 1, 0]\nintensity = 1";

fn still(p: &Path) -> (Vec<renderer::glam::Vec3>, Vec<String>) {
    let loaded = import::load(p).expect("loads");
    let s = loaded.scene;
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    let rs = RenderSettings { width: 32, height: 32, samples_per_pixel: 1 };
    (render(&ts, &s, &scene_camera(&s), &rs, &|_, _| {}).pixels, loaded.warnings)
}

fn is_red(p: &renderer::glam::Vec3) -> bool {
    p.x > 0.5 && p.y < 0.1
}

#[test]
fn a_checker_texture_shows_on_a_plane_in_its_linear_colours() {
    let dir = folder("plane");
    let (px, warnings) = still(&scene_file(&dir, "checker.png", LIGHT));
    assert!(warnings.is_empty(), "{warnings:?}");
    // Lit straight from above with intensity 1, diffuse 1: radiance is the texel itself.
    let red = px.iter().filter(|p| is_red(p)).count();
    let white = px.iter().filter(|p| p.min_element() > 0.95 && p.max_element() < 1.05).count();
    assert!(red > 200 && white > 200, "{red} red and {white} white of {} pixels", px.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_texture_is_a_warning_naming_the_file_and_the_plain_colour() {
    let dir = folder("missing");
    let (px, warnings) = still(&scene_file(&dir, "no_such.png", LIGHT));
    assert!(warnings.iter().any(|w| w.contains("no_such.png") && w.contains("checker")), "{warnings:?}");
    assert!(px.iter().all(|p| !is_red(p)), "no texture, so no red");
    assert!(px.iter().filter(|p| p.min_element() > 0.95).count() > 700, "the plain white diffuse");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn obj_texture_coordinates_reach_the_triangles_and_textures_need_a_diffuse_colour() {
    let dir = folder("obj");
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3\n";
    std::fs::write(dir.join("tri.obj"), obj).expect("write obj");
    let mesh = import::load(&dir.join("tri.obj")).expect("obj loads").scene;
    let uv = mesh.triangles[0].uv.expect("uv from vt");
    assert_eq!(uv[2], renderer::glam::DVec2::ONE);
    let bad = scene_file(&dir, "checker.png", "");
    let text = std::fs::read_to_string(&bad).expect("read").replace("diffuse = 1\n", "kind = \"mirror\"\n");
    std::fs::write(&bad, text).expect("write");
    let e = import::load(&bad).expect_err("a textured mirror").to_string();
    assert!(e.contains("scene.toml:") && e.contains("`phong` and `car_paint`"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn session(p: &Path, spp: u32, interleave: u32) -> FilmView {
    let s = import::load(p).expect("loads").scene;
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    let cam = scene_camera(&s);
    let settings =
        SessionSettings { preview: false, interleave, samples_per_pass: 8, ..SessionSettings::new(32, 32, spp) };
    let session =
        RenderSession::start(Arc::new(s), Arc::new(ts), cam, settings, SessionConfig::default()).expect("start");
    let v = session.wait_converged(Duration::from_secs(120)).expect("converges");
    session.stop();
    v
}

#[test]
fn the_filter_smooths_the_light_and_keeps_the_texture() {
    // Under a dim sky with a small sun, 4 light samples per camera sample, a plane's
    // irradiance is noisy but its texture is exact: filtered, the noise goes and the checker
    // stays as sharp as in a 256-sample reference.
    let dir = folder("filter");
    let sky =
        image::Rgb32FImage::from_fn(16, 8, |x, y| image::Rgb(if (x, y) == (4, 2) { [40.0; 3] } else { [0.3; 3] }));
    image::DynamicImage::ImageRgb32F(sky).save(dir.join("sky.hdr")).expect("save hdr");
    let p = scene_file(&dir, "checker.png", "[environment]\nfile = \"sky.hdr\"\nsamples = 4");
    let reference = session(&p, 256, 0);
    // The light's noise is measured inside the squares (where the reference is flat over a
    // pixel's 3 x 3 neighbourhood); along their edges the camera samples' own noise remains.
    let r = &reference.pixels;
    let flat: Vec<usize> = (0..32 * 32)
        .filter(|&i| {
            let (x, y) = (i % 32, i / 32);
            (1..31).contains(&x)
                && (1..31).contains(&y)
                && (0..9).all(|k| (r[(y + k / 3 - 1) * 32 + x + k % 3 - 1] - r[i]).abs().max_element() < 0.1)
        })
        .collect();
    assert!(flat.len() > 150, "{} flat pixels", flat.len());
    let rmse = |v: &FilmView| {
        let s: f64 = flat.iter().map(|&i| (v.pixels[i] - r[i]).as_dvec3().length_squared() / 3.0).sum();
        (s / flat.len() as f64).sqrt()
    };
    let (plain, filtered) = (session(&p, 2, 0), session(&p, 2, 5));
    assert!(rmse(&filtered) < 0.6 * rmse(&plain), "filtered {} against unfiltered {}", rmse(&filtered), rmse(&plain));
    // The texture is not blurred: the filter changes no pixel from red to white or back
    // (against the unfiltered frame of the same camera samples), but for a few edge pixels
    // whose samples straddle both colours and sit at the classifier's threshold.
    let red = |v: &FilmView| v.pixels.iter().map(|p| p.x > 2.0 * p.y + 0.2).collect::<Vec<_>>();
    let (want, got) = (red(&plain), red(&filtered));
    let flipped = want.iter().zip(&got).filter(|(a, b)| a != b).count();
    assert!(want.iter().filter(|r| **r).count() > 200 && flipped <= 6, "{flipped} pixels changed colour");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_obj_mesh_takes_its_map_kd_texture_from_the_mtl_library() {
    // A square of two triangles with vt corners, its material's map_Kd the checker (repeated
    // twice by -s), loaded by a scene file: the same red and white squares as on the plane.
    let dir = folder("mtl");
    let obj = "mtllib quad.mtl\nv -2 0 2\nv 2 0 2\nv 2 0 -2\nv -2 0 -2\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 1 0\n\
               usemtl mtlcheck\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";
    std::fs::write(dir.join("quad.obj"), obj).expect("write obj");
    std::fs::write(dir.join("quad.mtl"), "newmtl mtlcheck\nKd 1 1 1\nKs 0 0 0\nmap_Kd -s 2 2 checker.png\n")
        .expect("write mtl");
    let scene = scene_file(&dir, "checker.png", LIGHT);
    let text = std::fs::read_to_string(&scene).expect("read");
    let text = text.replace(
        "plane = { center = [0, 0, 0], normal = [0, 1, 0], size = 4 }\nmaterial = \"checker\"",
        "file = \"quad.obj\"",
    );
    assert!(text.contains("quad.obj"), "{text}");
    std::fs::write(&scene, text).expect("write");
    let loaded = import::load(&scene).expect("loads").scene;
    let m = loaded.shading.materials.iter().find(|m| m.name == "mtlcheck").expect("the library's material");
    assert_eq!(m.texture.as_ref().map(|t| t.scale), Some(renderer::glam::DVec2::splat(2.0)));
    let (px, warnings) = still(&scene);
    assert!(warnings.is_empty(), "{warnings:?}");
    let red = px.iter().filter(|p| is_red(p)).count();
    let white = px.iter().filter(|p| p.min_element() > 0.95 && p.max_element() < 1.05).count();
    assert!(red > 200 && white > 200, "{red} red and {white} white of {} pixels", px.len());
    let _ = std::fs::remove_dir_all(&dir);
}
