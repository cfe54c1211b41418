//! The move/rotate gizmo on the selected part (issue 18, item 4): a drag on the x arrow moves
//! the part along x by what the pointer's travel projects to, snapped as the placement fields
//! snap, the render restarts on the moved part, and the drag is one undo step; a drag on a
//! ring turns the part; a press on a handle neither orbits nor picks.

mod common;

use common::{click_at, drag, harness, idle, small};
use egui::{Key, Modifiers, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::DVec3;
use workbench::gui::gizmo::{GizmoMode, Handle, Snap};
use workbench::gui::viewport::{View, letterboxed};
use workbench::gui::{AppCommand, Workbench};

/// The largest x of the scene's patches as rendered (the teapot's: the ground is triangles).
fn right_of_patches(wb: &Workbench) -> f64 {
    wb.scene.patches.iter().map(|p| p.patch.bounds().max.x).fold(f64::NEG_INFINITY, f64::max)
}

/// The default scene, the teapot selected and seen from the front (its z ring faces the eye).
fn teapot_from_the_front() -> Harness<'static, Workbench> {
    let mut h = harness(Workbench::new(small(), None));
    h.run_steps(3);
    assert!(h.state().gizmo().is_none(), "no selection, no gizmo");
    h.get_by_label("teapot").click();
    h.run_steps(2);
    h.state_mut().apply([AppCommand::View(View::Front)]);
    h.run_steps(2);
    idle(&mut h);
    h
}

#[test]
fn dragging_the_x_arrow_moves_the_part_by_the_projected_travel_snapped_in_one_undo_step() {
    let mut h = teapot_from_the_front();
    h.state_mut().doc.units = Some("mm".into());
    let g = h.state().gizmo().expect("the gizmo on the selected teapot");
    let grab = g.grab_point(Handle { mode: GizmoMode::Move, axis: 0 }).expect("in view");
    let (camera, scenes, generation) =
        (h.state().camera, h.state().scenes_sent, h.state().session.as_ref().expect("a session").generation());
    let bounds_before = h.state().trace.bounds;
    let right_before = right_of_patches(h.state());

    // What 37 points along x stand for at the part's centre, by the viewport's projection.
    let shown = letterboxed(h.state().viewport_rect, h.state().film_size);
    let proj = inspectors::patch::Projector::new(&camera, shown).expect("in view");
    let step = 1e-3 * bounds_before.diagonal();
    let per_unit = (proj.project(g.centre + DVec3::X * step).expect("in view").x
        - proj.project(g.centre).expect("in view").x) as f64
        / step;
    let travel = 37.0;
    let want = travel / per_unit;
    drag(&mut h, grab, grab + Vec2::new(travel as f32, 0.0));

    let snap = Snap::for_size(bounds_before.diagonal());
    let t = h.state().doc.parts[0].translate;
    assert!((t.x - want).abs() <= 0.5 * snap.length + 1e-12, "moved {t} for {want}");
    assert!(((t.x / snap.length).round() * snap.length - t.x).abs() < 1e-12, "snapped to {}: {t}", snap.length);
    assert_eq!((t.y, t.z), (0.0, 0.0), "along x only");
    assert_eq!(h.state().camera, camera, "a drag on the gizmo does not orbit");
    assert!(h.state().pick.is_none(), "nor pick");
    let status = h.state().status.clone();
    assert!(status.starts_with("moved teapot: x +") && status.ends_with(" mm)"), "{status}");

    // The render restarts on the moved teapot.
    idle(&mut h);
    assert!(h.state().scenes_sent > scenes && h.state().session.as_ref().expect("a session").generation() > generation);
    let shift = right_of_patches(h.state()) - right_before;
    assert!((shift - t.x).abs() < 1e-9 * bounds_before.diagonal(), "the built scene moved {shift}, not {}", t.x);

    // One undo step for the whole drag.
    assert_eq!(h.state().history.undo_label(), Some("move teapot"));
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert_eq!(h.state().doc.parts[0].translate, DVec3::ZERO);
    assert!(h.state().history.undo_label().is_none(), "the drag was one step");
    idle(&mut h);
    assert_eq!(right_of_patches(h.state()), right_before);
}

#[test]
fn dragging_a_ring_turns_the_part_about_its_axis() {
    let mut h = teapot_from_the_front();
    h.key_press(Key::R);
    h.run_steps(2);
    assert_eq!(h.state().gizmo_state.mode, GizmoMode::Rotate);
    let g = h.state().gizmo().expect("in view");
    let (c, grab) =
        (g.origin().expect("in view"), g.grab_point(Handle { mode: GizmoMode::Rotate, axis: 2 }).expect("in view"));
    // A third of a right angle counter-clockwise on screen about the centre: the z ring faces
    // the eye, so the teapot turns +30 degrees about z.
    let a = -30f32.to_radians();
    let r = grab - c;
    let to = c + Vec2::new(r.x * a.cos() - r.y * a.sin(), r.x * a.sin() + r.y * a.cos());
    drag(&mut h, grab, to);
    let p = &h.state().doc.parts[0];
    assert!((p.rotate - DVec3::new(0.0, 0.0, 30.0)).length() < 1e-9, "{}", p.rotate);
    assert_eq!(p.translate, DVec3::ZERO);
    assert!(h.state().status.contains("about z +30.0°"), "{}", h.state().status);
    idle(&mut h);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert_eq!(h.state().doc.parts[0].rotate, DVec3::ZERO);
}

#[test]
fn a_click_on_a_handle_picks_nothing_and_the_menu_and_keys_switch_the_mode() {
    let mut h = teapot_from_the_front();
    let c = h.state().gizmo().expect("in view").origin().expect("in view");
    click_at(&mut h, c);
    assert!(h.state().pick.is_none(), "a click on the gizmo picks nothing: {}", h.state().status);
    assert_eq!(h.state().doc.parts[0].translate, DVec3::ZERO, "nor moves");
    // Without the gizmo (nothing selected) the same click picks the teapot behind it.
    h.state_mut().apply([AppCommand::SelectPart(None)]);
    assert!(h.state().gizmo().is_none());
    click_at(&mut h, c);
    assert!(h.state().pick.is_some(), "{}", h.state().status);

    h.get_by_label("Edit").click();
    h.run_steps(2);
    h.get_by_label_contains("Rotate the selected part").click();
    h.run_steps(2);
    assert_eq!(h.state().gizmo_state.mode, GizmoMode::Rotate);
    h.key_press(Key::G);
    h.run_steps(2);
    assert_eq!(h.state().gizmo_state.mode, GizmoMode::Move);
}
