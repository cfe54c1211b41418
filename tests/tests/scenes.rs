//! Every example scene in the repository's `scenes/` folder loads and renders a small image
//! with no NaN, infinite or negative value, and is not black.

use std::path::Path;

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
