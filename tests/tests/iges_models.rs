//! Every IGES model in `data/models/` (real files from SolidWorks, Euclid-Quantum, Autodesk
//! Studio, Rapidform, Open CASCADE, Geomagic, Rhino and a 1995 test suite): the input counts
//! the files hold, the patches the exact conversion makes (nothing approximated), the
//! measured error at the floating-point level (1e-12 of the diagonal, trim curves 1e-12 of
//! their domain), every patch with its source surface, and a framed view in which the model
//! covers a fair share of the pixels (no surface lost, no trim cutting everything away).

use std::path::Path;

use glam::DVec3;
use import::iges::{Options, load_iges};
use renderer::camera::Camera;
use renderer::trace_scene::{GeometrySettings, TraceScene};

/// file, input surfaces, trimmed surfaces, loops, 2D curves, output patches.
const MODELS: [(&str, usize, usize, usize, usize, usize); 19] = [
    ("iges/bearing.iges", 213, 213, 213, 941, 213),
    ("iges/beetle_front_hood.igs", 134, 134, 134, 600, 134),
    ("iges/bladex_root.iges", 1, 1, 1, 4, 79),
    ("iges/bladex_shaft.iges", 7, 7, 7, 30, 41),
    ("iges/bladex_tip.iges", 1, 1, 1, 4, 83),
    ("iges/bladex_upper.iges", 1, 1, 1, 4, 5753),
    ("iges/bracket.iges", 73, 73, 88, 370, 73),
    ("iges/example_45_faces.iges", 45, 45, 45, 188, 67),
    ("iges/hammer.iges", 45, 45, 48, 208, 162),
    ("iges/impeller.igs", 277, 277, 279, 1424, 4690),
    ("iges/single_rounded_cube.iges", 7, 7, 7, 30, 10),
    ("iges/sunglasses_lens.igs", 9, 0, 0, 0, 1521),
    ("iges/surf114.igs", 4, 0, 0, 0, 114),
    ("iges/testfile.igs", 1, 0, 0, 0, 1),
    ("occ/bottle.igs", 72, 72, 75, 276, 83),
    ("occ/bracket.igs", 65, 65, 81, 314, 138),
    ("occ/carbody.igs", 17, 17, 24, 79, 583),
    ("occ/holeplate.igs", 1, 1, 401, 404, 25),
    ("occ/knob.igs", 10, 10, 18, 46, 32),
];

#[test]
fn every_model_imports_within_tolerance_and_is_seen() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models");
    let mut failures = Vec::new();
    for (file, surfaces, trimmed, loops, curves, patches) in MODELS {
        let r = load_iges(&root.join(file), &Options::default()).unwrap_or_else(|e| panic!("{file}: {e}"));
        let rep = &r.report;
        let got = (rep.nurbs_surfaces, rep.trimmed_surfaces, rep.loops, rep.trim_curves, rep.patches);
        if got != (surfaces, trimmed, loops, curves, patches) {
            failures.push(format!("{file}: counts {got:?}"));
        }
        // Exact: every surface as its own rational pieces, checked against de Boor evaluation
        // of the file's NURBS at the floating-point level; trim curves likewise.
        // (surf114's power-basis patches meet only to 4e-6 inch at their seams, where the
        // measurement's grid evaluates the neighbour; inside they agree to rounding: iges.rs.)
        let kinds: usize = rep.patch_kinds.values().sum();
        let exact_to = if file == "iges/surf114.igs" { rep.tolerance } else { 1e-12 * rep.diagonal };
        if rep.failed != 0
            || !rep.skipped.is_empty()
            || rep.approximated_pieces != 0
            || rep.max_error > exact_to
            || rep.max_trim_error > 1e-12
            || kinds != rep.patches
        {
            failures.push(format!("{file}: {rep}"));
        }
        let covered: usize = r.scene.origins.iter().map(|o| o.patches.len()).sum();
        if covered != r.scene.patches.len() || r.scene.parts.is_empty() {
            failures.push(format!("{file}: {covered} of {} patches have an origin", r.scene.patches.len()));
        }
        // A 48 x 36 view from a corner direction: the model must be seen (a long thin shaft fills
        // 16 pixels of it, a lost surface or an everything-cutting trim none).
        let ts = TraceScene::build(&r.scene, &GeometrySettings::default());
        let cam = Camera::framing(&ts.bounds, DVec3::new(1.0, 0.7, 1.3), DVec3::Y, 40.0).frame(48, 36);
        let hits = (0..36 * 48)
            .filter(|k| ts.intersect(&cam.ray((k % 48) as f64 + 0.5, (k / 48) as f64 + 0.5)).is_some())
            .count();
        if hits < 12 {
            failures.push(format!("{file}: only {hits} of {} pixels see the model", 48 * 36));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
