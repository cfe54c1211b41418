//! The window's layout (issue 18, item 3): side panels fold from their own buttons and keep
//! their width whatever their tabs show; the film keeps its aspect in the viewport, and a new
//! viewport size restarts the render once it holds, not on every frame of a resize.

use std::time::Duration;

mod common;

use common::{harness, small};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use workbench::gui::viewport::{RESIZE_SETTLE, letterboxed};
use workbench::gui::{Settings, SideTab, Workbench};

/// Steps frames for `d` of wall time (the settle clock is real time).
fn run_for(h: &mut Harness<'_, Workbench>, d: Duration) {
    let t = std::time::Instant::now();
    while t.elapsed() < d {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    h.step();
}

#[test]
fn folding_a_panel_widens_the_viewport_and_the_film_follows_once_it_holds() {
    let mut h = harness(Workbench::new(small(), None));
    run_for(&mut h, RESIZE_SETTLE * 2);
    let (rect, film) = (h.state().viewport_rect, h.state().film_size);
    let sent = h.state().scenes_sent;
    assert!(rect.width() > 300.0 && rect.width() < 700.0, "{rect:?}");
    // The film fills the viewport: its aspect is the viewport's.
    let fit = letterboxed(rect, film);
    assert!(
        (fit.width() - rect.width()).abs() < 8.0 && (fit.height() - rect.height()).abs() < 8.0,
        "{fit:?} in {rect:?}"
    );

    h.get_by_label("fold the scene panel").click();
    h.run_steps(2);
    assert!(!h.state().settings.show_scene_panel);
    let wide = h.state().viewport_rect;
    assert!(wide.width() > rect.width() + 150.0, "{wide:?} after folding, was {rect:?}");
    // The old film stays on show (letterboxed) until the new size has held.
    assert_eq!(h.state().film_size, film, "the film waits for the size to settle");
    let shown = letterboxed(wide, h.state().film.size);
    assert!(shown.width() < wide.width() - 100.0, "letterboxed: {shown:?} in {wide:?}");
    run_for(&mut h, RESIZE_SETTLE * 2);
    let now = h.state().film_size;
    assert!(now[0] > film[0], "the film takes the wider viewport: {now:?}, was {film:?}");
    assert_eq!(h.state().scenes_sent, sent, "a resize renders the same scene again, nothing more");

    h.get_by_label("show the scene panel").click();
    h.run_steps(2);
    assert!(h.state().settings.show_scene_panel);
    assert!((h.state().viewport_rect.width() - rect.width()).abs() < 2.0, "the panel comes back at its width");
}

#[test]
fn the_side_panel_keeps_its_width_whatever_its_tab_shows() {
    let mut h = harness(Workbench::new(small(), None));
    h.run_steps(4);
    let width = |h: &Harness<'_, Workbench>| h.state().viewport_rect.width();
    let before = width(&h);
    // A message far wider than the panel, in the Messages tab.
    h.state_mut().status = "x".repeat(600);
    h.state_mut().side_tab = SideTab::Messages;
    h.run_steps(6);
    for tab in [SideTab::Inspector, SideTab::LightSamples, SideTab::Btf, SideTab::Materials] {
        h.state_mut().side_tab = tab;
        h.run_steps(4);
        assert!((width(&h) - before).abs() < 1.0, "{tab:?}: viewport {} wide, was {before}", width(&h));
    }

    h.get_by_label("fold the side panel").click();
    h.run_steps(2);
    assert!(!h.state().settings.show_side_panel);
    assert!(width(&h) > before + 200.0);
}

#[test]
fn samples_per_pixel_never_go_back_while_the_image_refines() {
    let settings = Settings { samples_per_pixel: 16, ..small() };
    let mut h = harness(Workbench::new(settings, None));
    run_for(&mut h, RESIZE_SETTLE * 2);
    let generation = h.state().session.as_ref().expect("a session").stats().generation;
    let mut last = 0;
    for _ in 0..3000 {
        h.step();
        let st = h.state().session.as_ref().expect("a session").stats();
        assert_eq!(st.generation, generation, "nothing changed: the film never restarts");
        assert!(st.samples_per_pixel >= last, "{} spp after {last}", st.samples_per_pixel);
        last = st.samples_per_pixel;
        if st.converged {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(last, 16, "the image converged");
}
