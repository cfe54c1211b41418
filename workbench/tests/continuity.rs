//! The continuity check in the workbench (issue 21, item 2) and the curvature legend (item
//! 3): View > Continuity check runs the check on the model on show off the UI thread, lists
//! the worst edges (a click frames one), draws the failing ones over the viewport in the
//! colour of the tolerance they fail, and follows the tolerances; the curvature analysis
//! draws its colour scale with the values `freeform render` prints.

use std::path::{Path, PathBuf};

use egui::epaint::{ColorMode, Shape};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::DVec3;
use renderer::analysis::Analysis;
use workbench::gui::continuity::FAIL_COLOURS;
use workbench::gui::{AppCommand, Workbench};

mod common;
use common::{harness, idle, settle, small};

/// Bicubic Bézier patches in Newell's format (a count, 16 one-based indices a patch, the
/// vertices), each a flat-or-tilted unit square: a smooth join at y = 0, a 4 degree kink at
/// y = 3 and a 0.0005 gap at y = 6 (each pair meeting at x = 1).
fn write_model(dir: &Path) -> PathBuf {
    let square = |x0: f64, deg: f64, y0: f64, dz: f64| -> Vec<DVec3> {
        let (s, c) = deg.to_radians().sin_cos();
        (0..16)
            .map(|k| {
                let (i, j) = ((k % 4) as f64 / 3.0, (k / 4) as f64 / 3.0);
                DVec3::new(x0 + i * c, y0 + j, i * s + dz)
            })
            .collect()
    };
    let patches = [
        square(0.0, 0.0, 0.0, 0.0),
        square(1.0, 0.0, 0.0, 0.0),
        square(0.0, 0.0, 3.0, 0.0),
        square(1.0, 4.0, 3.0, 0.0),
        square(0.0, 0.0, 6.0, 0.0),
        square(1.0, 0.0, 6.0, 0.0005),
    ];
    let mut text = format!("{}\n", patches.len());
    for p in 0..patches.len() {
        let ids: Vec<String> = (0..16).map(|k| (16 * p + k + 1).to_string()).collect();
        text += &format!("{}\n", ids.join(","));
    }
    text += &format!("{}\n", 16 * patches.len());
    for q in patches.iter().flatten() {
        text += &format!("{},{},{}\n", q.x, q.y, q.z);
    }
    std::fs::create_dir_all(dir).expect("a temporary directory");
    let path = dir.join("seams.txt");
    std::fs::write(&path, text).expect("the model written");
    path
}

/// The solid colours of the lines and paths the last frame painted.
fn stroke_colours(h: &Harness<'_, Workbench>) -> Vec<egui::Color32> {
    fn walk(s: &Shape, out: &mut Vec<egui::Color32>) {
        match s {
            Shape::Vec(v) => v.iter().for_each(|x| walk(x, out)),
            Shape::LineSegment { stroke, .. } => out.push(stroke.color),
            Shape::Path(p) => {
                if let ColorMode::Solid(c) = p.stroke.color {
                    out.push(c);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    h.output().shapes.iter().for_each(|c| walk(&c.shape, &mut out));
    out
}

/// The texts the last frame painted.
fn texts(h: &Harness<'_, Workbench>) -> Vec<String> {
    fn walk(s: &Shape, out: &mut Vec<String>) {
        match s {
            Shape::Vec(v) => v.iter().for_each(|x| walk(x, out)),
            Shape::Text(t) => out.push(t.galley.text().to_string()),
            _ => {}
        }
    }
    let mut out = Vec::new();
    h.output().shapes.iter().for_each(|c| walk(&c.shape, &mut out));
    out
}

#[test]
fn the_continuity_window_lists_frames_and_draws_the_failing_edges() {
    let dir = std::env::temp_dir().join(format!("freeform-continuity-{}", std::process::id()));
    let model = write_model(&dir);
    let mut h = harness(Workbench::new(small(), Some(model)));
    idle(&mut h);
    assert_eq!(h.state().scene.patches.len(), 6, "{}", h.state().status);
    assert!(!h.state().continuity.running() && h.state().continuity.result.is_none(), "nothing runs unasked");
    h.get_by_label("View").click();
    h.run_steps(2);
    h.get_by_label("Continuity check…").click();
    h.run_steps(1);
    settle(&mut h, "the check", |w| w.continuity.is_current(&w.trace) && !w.continuity.running());
    let w = h.state();
    let c = w.continuity.result.as_ref().expect("a report");
    assert_eq!(c.report.edges.len(), 3, "one seam a pair: {:?}", c.report.edges);
    // Worst first: the kink (40 times its tolerance), the gap (0.0005 against 1e-5 of the
    // diagonal), the smooth join.
    let pair = |k: usize| c.rows[k].edge.a.patch.min(c.rows[k].edge.b.patch);
    assert_eq!([pair(0), pair(1), pair(2)], [2, 4, 0]);
    assert!((c.rows[0].edge.g1 - 4.0).abs() < 1e-6 && (c.rows[1].edge.g0 - 0.0005).abs() < 1e-9);
    // The failing two over the viewport, the kink in G1's colour and the gap in G0's.
    let lines = w.continuity.overlay_lines(&w.trace);
    let colours: Vec<_> = lines.iter().map(|l| (l.0, l.2)).collect();
    assert_eq!(colours, [(0, FAIL_COLOURS[1]), (1, FAIL_COLOURS[0])]);
    h.run_steps(2);
    let painted = stroke_colours(&h);
    assert!(painted.contains(&FAIL_COLOURS[0]) && painted.contains(&FAIL_COLOURS[1]), "the edges are drawn");
    assert!(!painted.contains(&FAIL_COLOURS[2]));
    // A click on the worst row frames the camera on the kinked edge (x = 1, y from 3 to 4).
    let before = h.state().camera;
    h.get_by_label("edge 1").click();
    h.run_steps(2);
    let cam = h.state().camera;
    assert!((cam.target - DVec3::new(1.0, 3.5, 0.0)).length() < 1e-6, "framed on the edge: {:?}", cam.target);
    assert!((cam.eye - cam.target).length() < (before.eye - before.target).length(), "closer in");
    assert_eq!(h.state().continuity.selected, Some(0));
    // A looser kink tolerance: the same report, the kink no longer drawn.
    h.state_mut().continuity.g1 = 5.0;
    h.run_steps(2);
    let w = h.state();
    assert!(!w.continuity.running(), "G1 needs no new check");
    let lines = w.continuity.overlay_lines(&w.trace);
    assert_eq!(lines.iter().map(|l| l.2).collect::<Vec<_>>(), [FAIL_COLOURS[0]]);
    // A wider gap tolerance widens the search: checked again, and nothing fails.
    h.state_mut().continuity.g0 = Some(1e-3);
    h.run_steps(1);
    settle(&mut h, "the second check", |w| !w.continuity.running() && w.continuity.is_current(&w.trace));
    let w = h.state();
    assert!((w.continuity.result.as_ref().expect("a report").report.near - 1e-2).abs() < 1e-15);
    assert!(w.continuity.overlay_lines(&w.trace).is_empty());
    // Closed, the window draws nothing over the viewport (the gap tolerance back, so an edge
    // fails again).
    h.state_mut().continuity.g0 = None;
    settle(&mut h, "the third check", |w| !w.continuity.running() && w.continuity.is_current(&w.trace));
    assert_eq!(h.state().continuity.overlay_lines(&h.state().trace).len(), 1);
    h.get_by_label("Close window").click();
    h.run_steps(2);
    assert!(!h.state().continuity.open);
    assert!(h.state().continuity.overlay_lines(&h.state().trace).is_empty());
    assert!(!stroke_colours(&h).contains(&FAIL_COLOURS[0]), "nothing drawn once closed");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_curvature_analysis_draws_its_legend_over_the_viewport() {
    let mut h = harness(Workbench::new(small(), None));
    idle(&mut h);
    h.run_steps(2);
    assert!(!texts(&h).iter().any(|t| t.contains("curvature (")), "no legend while lit");
    h.state_mut().apply([AppCommand::SetAnalysis(Analysis::named("curvature"))]);
    h.run_steps(3);
    let w = h.state();
    let map = *w.scene.shading.analysis.as_ref().and_then(|a| a.legend()).expect("the resolved map");
    let shown = texts(&h);
    assert!(shown.contains(&workbench::analysis_args::legend_title(&map)), "{shown:?}");
    for v in workbench::analysis_args::legend_values(&map) {
        assert!(shown.contains(&v), "the tick {v} is labelled: {shown:?}");
    }
    // Another map, another legend: the log scale's title says so.
    let Some(Analysis::Curvature(mut c)) = Analysis::named("curvature") else { panic!("curvature") };
    c.log = true;
    h.state_mut().apply([AppCommand::SetAnalysis(Some(Analysis::Curvature(c)))]);
    h.run_steps(3);
    assert!(texts(&h).iter().any(|t| t.ends_with(", log scale)")));
    h.state_mut().apply([AppCommand::SetAnalysis(Analysis::named("zebra"))]);
    h.run_steps(3);
    assert!(!texts(&h).iter().any(|t| t.contains("curvature (")), "zebra has no legend");
}
