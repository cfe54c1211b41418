//! What the kittest suites share: a small, fast film, the harness, and steps that wait for
//! the workbench's background work.
#![allow(dead_code)]

use std::time::Duration;

use egui::Pos2;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use workbench::gui::{Settings, Workbench};

pub fn small() -> Settings {
    Settings { render_scale: 0.125, samples_per_pixel: 2, ..Settings::default() }
}

pub fn harness(wb: Workbench) -> Harness<'static, Workbench> {
    Harness::builder().with_size(egui::vec2(1100.0, 700.0)).build_ui_state(|ui, wb: &mut Workbench| wb.ui(ui), wb)
}

/// Steps the UI until `done` holds (the UI thread never blocks, so background work needs
/// frames and a little time to arrive).
pub fn settle(h: &mut Harness<'_, Workbench>, what: &str, done: impl Fn(&Workbench) -> bool) {
    for _ in 0..4000 {
        h.step();
        if done(h.state()) {
            return;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("gave up waiting for {what}; status: {}", h.state().status);
}

/// Clicks the widget labelled `label` and lets the UI react (a popup or a new row shows in
/// the frame after the click).
pub fn click(h: &mut Harness<'_, Workbench>, label: &str) {
    h.get_by_label(label).click();
    h.run_steps(3);
}

pub fn idle(h: &mut Harness<'_, Workbench>) {
    settle(h, "the job", |w| w.job.is_none());
}

/// Presses at `from`, moves to `to` over a few frames and releases there.
pub fn drag(h: &mut Harness<'_, Workbench>, from: Pos2, to: Pos2) {
    h.hover_at(from);
    h.step();
    h.drag_at(from);
    h.step();
    for k in 1..=4 {
        h.hover_at(from + (to - from) * (k as f32 / 4.0));
        h.step();
    }
    h.drop_at(to);
    h.run_steps(2);
}

/// A click at `p` (quick enough to be one: kittest's frames are a quarter second apart).
pub fn click_at(h: &mut Harness<'_, Workbench>, p: Pos2) {
    h.hover_at(p);
    h.step();
    h.drag_at(p);
    h.step();
    h.drop_at(p);
    h.run_steps(2);
}
