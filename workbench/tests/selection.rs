//! Selecting parts (issue 18, item 4): the name selects, the box beside it hides, and the
//! selected part's patches are what the viewport outlines.

mod common;

use common::{click_at, harness, small};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use workbench::gui::Workbench;

#[test]
fn the_name_selects_the_box_hides_and_the_selection_is_outlined() {
    let mut h = harness(Workbench::new(small(), None));
    h.run_steps(3);
    assert_eq!(h.state().selected_part, None);
    assert!(!h.state().highlight.1.contains(&true), "nothing outlined");

    h.get_by_label("teapot").click();
    h.run_steps(3);
    assert_eq!(h.state().selected_part, Some(0));
    assert!(h.state().doc.parts[0].visible, "selecting does not hide");
    let marked = &h.state().highlight.1;
    assert_eq!(marked.len(), h.state().scene.patches.len());
    assert!(marked.iter().all(|&m| m), "every teapot patch is outlined: {marked:?}");
    // The translate fields give the step the scene's size calls for.
    assert!(h.query_by_label_contains("translate").is_some());

    // The ground is triangles: selected, no patch is marked; its box hides it.
    h.get_by_label("ground").click();
    h.run_steps(3);
    assert_eq!(h.state().selected_part, Some(1));
    assert!(!h.state().highlight.1.contains(&true));
    h.get_by_label("show ground").click();
    h.run_steps(3);
    assert!(!h.state().doc.parts[1].visible);
    assert_eq!(h.state().selected_part, Some(1), "hiding keeps the selection");

    // A second click on the selected name clears the selection.
    h.get_by_label("ground").click();
    h.run_steps(3);
    assert_eq!(h.state().selected_part, None);
}

#[test]
fn the_o_key_and_the_camera_menu_switch_to_orthographic_and_standard_views_keep_it() {
    use egui::Key;
    let mut h = harness(Workbench::new(small(), None));
    h.run_steps(3);
    let before = h.state().camera;
    assert!(!before.orthographic);
    h.key_press(Key::O);
    h.run_steps(2);
    let c = h.state().camera;
    assert!(c.orthographic && c.eye == before.eye && c.target == before.target, "{c:?}");
    h.state_mut().apply([workbench::gui::AppCommand::View(workbench::gui::viewport::View::Top)]);
    assert!(h.state().camera.orthographic, "a standard view keeps the projection");
    // The session renders it: a converged image of the teapot from above.
    let session = h.state().session.as_ref().expect("a session");
    let film = session.wait_converged(std::time::Duration::from_secs(60)).expect("converges");
    assert!(film.aux.iter().any(|a| a.patch != u32::MAX), "the teapot is in the orthographic view");
    // Through the menu: back to perspective.
    h.get_by_label("Camera").click();
    h.run_steps(2);
    h.get_by_label("Orthographic (O)").click();
    h.run_steps(2);
    assert!(!h.state().camera.orthographic);
}

#[test]
fn a_click_that_closes_a_popup_picks_nothing() {
    use egui::Role;
    let mut h = harness(Workbench::new(small(), None));
    h.run_steps(3);
    let centre = h.state().viewport_rect.center();
    let click_centre = |h: &mut Harness<'_, Workbench>| click_at(h, centre);
    h.get_by_role_and_label(Role::ComboBox, "variant").click();
    h.run_steps(2);
    assert!(h.query_by_label("(scene materials)").is_some());
    click_centre(&mut h);
    assert!(h.state().pick.is_none(), "the click closed the popup and picked nothing");
    click_centre(&mut h);
    assert!(h.state().pick.is_some(), "the next click picks the teapot: {}", h.state().status);
}
