//! The build estimate that scenes too big for memory are refused by: its sub-patch count
//! against the build's own, on models placed many times (where a regular sample would see one
//! patch of each) and on exact CAD models (trims only remove pieces: an upper bound).

use std::path::Path;

use import::iges::{Options, load_iges};
use renderer::trace_scene::{GeometrySettings, TraceScene};

#[test]
fn the_estimate_counts_the_pieces_the_build_makes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models");
    let text = std::fs::read_to_string(root.join("teapot_newell_32patches_306verts.txt")).expect("teapot");
    let (teapot, _) = import::bezier_text::parse_bezier_text(&text, Path::new("teapot")).expect("parse");
    // 64 teapots: 2,048 patches, twice the sample.
    let mut scene = renderer::scene::Scene::default();
    for k in 0..64 {
        let shift = glam::DVec3::new(k as f64 * 4.0, 0.0, 0.0);
        scene.geometry_mut().patches.extend(teapot.iter().map(|p| renderer::scene::ScenePatch {
            patch: renderer::geometry::bezier_patch::BezierPatch::new(p.cp.map(|c| c + shift)).into(),
            material: 0,
        }));
    }
    let settings = GeometrySettings::default();
    let e = TraceScene::estimate(&scene, &settings);
    let actual = TraceScene::build(&scene, &settings).stats.subpatches as f64;
    eprintln!("64 teapots: estimate {:.0}, built {actual}", e.pieces);
    assert!((e.pieces / actual - 1.0).abs() < 0.05, "estimate {} vs {actual}", e.pieces);
    for name in ["bottle.igs", "carbody.igs", "knob.igs"] {
        let scene = load_iges(&root.join("occ").join(name), &Options::default()).expect(name).scene;
        let e = TraceScene::estimate(&scene, &settings);
        let actual = TraceScene::build(&scene, &settings).stats.subpatches as f64;
        eprintln!("{name}: estimate {:.0}, built {actual}", e.pieces);
        assert!(e.pieces >= actual && e.pieces < 2.0 * actual, "{name}: estimate {} vs {actual}", e.pieces);
        assert!(e.peak_bytes > 0);
    }
}
