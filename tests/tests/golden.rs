//! The default scene's image, guarded by a golden image with a tolerance. To accept a
//! deliberate change: `FREEFORM_UPDATE_GOLDEN=1 cargo nextest run --release -E 'test(golden)'`
//! and look at the new `tests/golden/default_scene_160x120.png` before committing it.

use std::path::PathBuf;

use renderer::render::{RenderSettings, render, scene_camera};
use renderer::trace_scene::{GeometrySettings, TraceScene};

#[test]
fn default_scene_matches_the_golden_image() {
    let scene = import::default_scene();
    let ts = TraceScene::build(&scene, &GeometrySettings::default());
    let s = RenderSettings { width: 160, height: 120, samples_per_pixel: 4 };
    let film = render(&ts, &scene, &scene_camera(&scene), &s, &|_, _| {});
    let got = film.to_srgb8();
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden/default_scene_160x120.png");
    if std::env::var_os("FREEFORM_UPDATE_GOLDEN").is_some() {
        image::save_buffer(&path, &got, 160, 120, image::ExtendedColorType::Rgb8).expect("write golden");
    }
    let golden = image::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8();
    assert_eq!(golden.dimensions(), (160, 120));
    let diffs: Vec<i32> = golden.as_raw().iter().zip(&got).map(|(&a, &b)| (a as i32 - b as i32).abs()).collect();
    let mean = diffs.iter().sum::<i32>() as f64 / diffs.len() as f64;
    let large = diffs.iter().filter(|&&d| d > 24).count();
    assert!(mean < 1.0 && large < 40, "image differs from the golden: mean {mean:.3}, {large} channels off by > 24");
}
