//! Surface analysis in the workbench (issue 21): View > Analysis and F6 switch the mode on the
//! built geometry (the `TraceScene` stays the same object), the session shows it with the
//! direct mode and linear colours, and a moved camera takes the view-dependent settings along.

use std::sync::Arc;

use egui::Key;
use egui_kittest::kittest::Queryable;
use renderer::analysis::Analysis;
use workbench::gui::{AppCommand, Workbench};

mod common;
use common::{harness, idle, settle, small};

#[test]
fn switching_analysis_modes_reshades_without_rebuilding_geometry() {
    let mut h = harness(Workbench::new(small(), None));
    idle(&mut h);
    settle(&mut h, "the first image", |w| w.session.as_ref().is_some_and(|s| s.stats().samples_per_pixel > 0));
    let trace = h.state().trace.clone();
    let scenes = h.state().scenes_sent;
    // F6 steps off -> zebra -> curvature -> isoparms -> draft -> highlight -> off.
    let mut seen = Vec::new();
    for _ in 0..6 {
        h.key_press(Key::F6);
        h.run_steps(2);
        seen.push(h.state().analysis.map(|a| a.name()));
        let w = h.state();
        assert!(Arc::ptr_eq(&trace, &w.trace), "the geometry is not rebuilt");
        assert_eq!(
            w.scene.shading.analysis.map(|a| a.name()),
            w.analysis.map(|a| a.name()),
            "the session's scene shows it"
        );
        if w.analysis.is_some() {
            assert_eq!(w.session_settings().integrator, renderer::integrator::Integrator::Direct);
            assert_eq!(w.tone_shown().operator, renderer::tonemap::Operator::Linear);
        }
    }
    assert_eq!(seen, [Some("zebra"), Some("curvature"), Some("isoparms"), Some("draft"), Some("highlight"), None]);
    assert!(h.state().scenes_sent >= scenes + 6, "each switch sent the shading");
    // The zebra follows the camera: its resolved bars are the camera's up after a move.
    h.state_mut().apply([AppCommand::SetAnalysis(Analysis::named("zebra"))]);
    h.run_steps(2);
    let mut cam = h.state().camera;
    cam.eye += glam::DVec3::new(1.5, 0.7, -0.4);
    h.state_mut().apply([AppCommand::SetCamera(cam)]);
    let back = (cam.eye - cam.target).normalize();
    // The bars lie in the new view plane once the camera has gone to the session.
    settle(
        &mut h,
        "the zebra following the camera",
        |w| matches!(w.scene.shading.analysis, Some(Analysis::Zebra(z)) if z.frame[0].dot(back).abs() < 1e-9),
    );
    assert!(Arc::ptr_eq(&trace, &h.state().trace));
    // The View menu lists the modes.
    h.get_by_label("View").click();
    h.run_steps(2);
    h.get_by_label("curvature").click();
    h.run_steps(2);
    assert_eq!(h.state().analysis.map(|a| a.name()), Some("curvature"));
}

#[test]
fn two_picks_measure_their_distance_and_the_inspector_shows_the_curvatures() {
    let mut h = harness(Workbench::new(small(), None));
    idle(&mut h);
    let [w, hh] = h.state().film_size;
    let (cx, cy) = (w as f64 * 0.5, hh as f64 * 0.5);
    h.state_mut().apply([AppCommand::Pick { x: cx, y: cy }]);
    let first = h.state().pick.clone().expect("the teapot at the centre");
    assert!(first.previous.is_none());
    let k = first.patch().and_then(|p| p.curvature).expect("a patch's curvatures");
    assert!(k.min <= k.max && (k.gaussian - k.min * k.max).abs() <= 1e-9 * k.gaussian.abs().max(1e-12));
    h.state_mut().apply([AppCommand::Pick { x: cx + 3.0, y: cy + 2.0 }]);
    let second = h.state().pick.clone().expect("the teapot again");
    let prev = second.previous.as_deref().expect("the last pick kept");
    assert_eq!(prev.point, first.point);
    let rows = second.rows();
    let dist = rows.iter().find(|(k, _)| *k == "Distance from the last pick").expect("the distance row");
    let want = (second.point - first.point).length();
    assert!(dist.1.starts_with(&format!("{want:.6}")), "{} against {want}", dist.1);
    assert!(rows.iter().any(|(k, _)| *k == "Principal curvatures (radii)"));
}
