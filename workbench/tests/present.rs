//! Design reviews through egui_kittest: bookmarks saved in and restored from scene files,
//! timed transitions that end exactly on the bookmark, presentation mode hiding and restoring
//! the panels, variants switched from the keyboard.

use std::path::PathBuf;

use egui::Key;
use egui_kittest::kittest::Queryable;
use glam::DVec3;
use import::scene_file::Bookmark;
use renderer::camera::Camera;
use workbench::gui::{AppCommand, SideTab, Workbench};

mod common;
use common::{click, harness, idle, settle, small};

const SCENE: &str = "[[material]]\nname = \"body\"\ndiffuse = [0.8, 0.1, 0.1]\n\
     [[object]]\nname = \"pot\"\nfile = \"teapot.txt\"\nmaterial = \"body\"\nrotate = [-90, 0, 0]\n\
     [[variant]]\nname = \"blue\"\n[[variant.material]]\nname = \"body\"\ndiffuse = [0.1, 0.2, 0.8]\n\
     [[bookmark]]\nname = \"front\"\neye = [0, 1.5, 9]\ntarget = [0, 1, 0]\nfov = 30\n\
     [[bookmark]]\nname = \"top\"\neye = [0.5, 9, 0.25]\ntarget = [0, 0.5, 0]\nup = [0, 0, -1]\nfov = 45\n";

fn fixture(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("freeform-present-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let teapot =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/teapot_newell_32patches_306verts.txt");
    std::fs::copy(teapot, dir.join("teapot.txt")).expect("copy the teapot");
    std::fs::write(dir.join("scene.toml"), SCENE).expect("write");
    dir
}

fn opened(dir: &std::path::Path) -> egui_kittest::Harness<'static, Workbench> {
    let mut h = harness(Workbench::new(small(), Some(dir.join("scene.toml"))));
    idle(&mut h);
    assert_eq!(h.state().doc.parts[0].part.name, "pot", "{}", h.state().status);
    h
}

#[test]
fn gui_bookmarks_are_listed_and_round_trip_through_a_scene_file() {
    let dir = fixture("round-trip");
    let mut h = opened(&dir);
    let marks = h.state().doc.bookmarks.clone();
    let names: Vec<&str> = marks.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["front", "top"]);
    assert_eq!(
        marks[1].camera,
        Camera::look_at(DVec3::new(0.5, 9.0, 0.25), DVec3::new(0.0, 0.5, 0.0), -DVec3::Z, 45.0)
    );
    // Listed in the Views tab, with their keys.
    click(&mut h, "Views");
    assert_eq!(h.state().side_tab, SideTab::Views);
    h.get_by_label("1  front");
    h.get_by_label("2  top");
    // The current view kept as a third bookmark, from the panel: an edit, undoable.
    let mut cam = h.state().camera;
    cam.eye += DVec3::new(0.31, -0.2, 0.77);
    h.state_mut().apply([AppCommand::SetCamera(cam)]);
    click(&mut h, "Add the current view");
    assert_eq!(h.state().doc.bookmarks.len(), 3);
    assert_eq!(h.state().doc.bookmarks[2], Bookmark { name: "view 3".into(), camera: cam });
    assert!(h.state().title().ends_with('*'), "a new bookmark is an unsaved edit");
    h.get_by_label("3  view 3");
    h.state_mut().apply([AppCommand::Undo]);
    assert_eq!(h.state().doc.bookmarks.len(), 2);
    h.state_mut().apply([AppCommand::Redo]);
    // Deleted from its button, and back.
    click(&mut h, "delete front");
    assert_eq!(h.state().doc.bookmarks.iter().map(|b| b.name.as_str()).collect::<Vec<_>>(), ["top", "view 3"]);
    h.state_mut().apply([AppCommand::Undo]);
    // Saved and opened again: the same bookmarks, exactly.
    let saved = dir.join("saved.toml");
    assert!(h.state_mut().save_to(saved.clone()), "{}", h.state().status);
    let text = std::fs::read_to_string(&saved).expect("reads");
    assert_eq!(text.matches("[[bookmark]]").count(), 3, "{text}");
    let mut again = harness(Workbench::new(small(), Some(saved)));
    idle(&mut again);
    let back = again.state().doc.bookmarks.clone();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(back, h.state().doc.bookmarks);
    assert_eq!(back[..2], marks[..]);
}

#[test]
fn gui_a_transition_eases_to_the_bookmark_and_ends_exactly_on_it() {
    let dir = fixture("transition");
    let mut h = opened(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    let start = h.state().camera;
    let top = h.state().doc.bookmarks[1].camera;
    h.key_press(Key::Num2);
    h.step();
    assert_eq!(h.state().present.current, Some(1));
    assert!(h.state().present.transition.is_some(), "a timed move, not a jump");
    // On the way (kittest frames are a quarter second apart; the move takes 1.5 s).
    let mid = h.state().camera;
    assert!(mid != start && mid != top, "{mid:?}");
    settle(&mut h, "the move to end", |w| w.present.transition.is_none());
    assert_eq!(h.state().camera, top, "exactly the bookmark");
    // And the session renders that view.
    settle(&mut h, "the session to take the view", |w| {
        w.session.as_ref().is_some_and(|s| s.stats().converged && s.stats().generation == s.generation())
    });
    assert_eq!(h.state().camera, top);
    // Key 1 goes back; steering stops the move where it is.
    h.key_press(Key::Num1);
    h.step();
    let fly = h.state().camera;
    h.state_mut().apply([AppCommand::SetCamera(Camera { eye: fly.eye + DVec3::X * 0.1, ..fly })]);
    assert!(h.state().present.transition.is_some(), "a camera command alone does not stop it");
    // The turntable turns about the target, keeping the distance.
    h.state_mut().apply([AppCommand::Turntable(true)]);
    assert!(h.state().present.transition.is_none());
    let before = h.state().camera;
    h.run_steps(4);
    let after = h.state().camera;
    assert!(after.eye != before.eye && after.target == before.target);
    let r = |c: &Camera| (c.eye - c.target).length();
    assert!((r(&after) - r(&before)).abs() < 1e-9 * r(&before));
}

#[test]
fn gui_presentation_mode_hides_and_restores_the_panels() {
    let dir = fixture("present");
    let mut h = opened(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    let panels = ["fold the scene panel", "fold the side panel", "File"];
    for p in panels {
        assert!(h.query_by_label(p).is_some(), "{p} before");
    }
    h.key_press(Key::F5);
    h.run_steps(2);
    assert!(h.state().present.presenting && h.state().present.full_screen);
    for p in panels {
        assert!(h.query_by_label(p).is_none(), "{p} hidden while presenting");
    }
    h.get_by_label("scene materials");
    // A bookmark and a variant from the keyboard: the caption names both.
    h.key_press(Key::Num1);
    h.key_press(Key::ArrowRight);
    h.run_steps(2);
    assert_eq!(h.state().doc.variant, Some(0));
    h.get_by_label("front  ·  blue");
    h.key_press(Key::ArrowRight);
    h.run_steps(2);
    assert_eq!(h.state().doc.variant, None, "round the list: the scene's own materials");
    h.key_press(Key::ArrowLeft);
    h.run_steps(2);
    assert_eq!(h.state().doc.variant, Some(0));
    // Escape ends it: the panels as they were, the window no longer full screen.
    h.key_press(Key::Escape);
    h.run_steps(2);
    assert!(!h.state().present.presenting && !h.state().present.full_screen);
    for p in panels {
        assert!(h.query_by_label(p).is_some(), "{p} restored");
    }
    assert!(h.state().settings.show_scene_panel && h.state().settings.show_side_panel);
    // A folded panel stays folded through a presentation.
    click(&mut h, "fold the scene panel");
    h.state_mut().apply([AppCommand::Present(true)]);
    h.run_steps(2);
    assert!(h.query_by_label("show the scene panel").is_none());
    h.state_mut().apply([AppCommand::Present(false)]);
    h.run_steps(2);
    assert!(h.query_by_label("show the scene panel").is_some() && !h.state().settings.show_scene_panel);
}

#[test]
fn gui_a_still_renders_off_the_ui_thread_with_progress_and_cancels() {
    let dir = fixture("still");
    let mut h = opened(&dir);
    h.state_mut().apply([AppCommand::RenderStill]);
    h.run_steps(2);
    h.get_by_label("Render still");
    // A large still: its progress shows, the viewport's session waits, Cancel ends it.
    let big = dir.join("big.png");
    if let Some(f) = &mut h.state_mut().still_form {
        (f.width, f.height, f.samples, f.path) = (2400, 1800, 1024, big.display().to_string());
    }
    click(&mut h, "Render");
    assert!(h.state().still.is_some() && h.state().still_form.is_none(), "{}", h.state().status);
    settle(&mut h, "the viewport to pause", |w| w.session.as_ref().is_some_and(|s| s.is_paused()));
    h.get_by_label("Rendering a still");
    click(&mut h, "Cancel");
    assert!(h.state().still.is_none());
    settle(&mut h, "the viewport to go on", |w| w.session.as_ref().is_some_and(|s| !s.is_paused()));
    // A small one is written when its last pass lands.
    h.state_mut().apply([AppCommand::RenderStill]);
    h.run_steps(2);
    let small_png = dir.join("small.png");
    if let Some(f) = &mut h.state_mut().still_form {
        (f.width, f.height, f.samples, f.path) = (64, 48, 4, small_png.display().to_string());
    }
    click(&mut h, "Render");
    settle(&mut h, "the still", |w| w.still.is_none());
    let img = image::open(&small_png).map(|i| (i.width(), i.height()));
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(img.ok(), Some((64, 48)), "{}", h.state().status);
    assert!(!big.exists());
    assert!(h.state().status.starts_with("wrote the still"), "{}", h.state().status);
}

#[test]
fn gui_a_scene_file_opens_with_each_surface_in_its_own_material() {
    // Two CAD objects in their own materials over a ground (the presenter's scene has one).
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/exterior.toml");
    let mut h = harness(Workbench::new(small(), Some(path)));
    idle(&mut h);
    let w = h.state();
    let names = |s: &renderer::scene::Scene| -> Vec<String> {
        let mut v: Vec<String> =
            s.patches.iter().map(|p| s.shading.material(p.material).name.clone()).collect::<Vec<_>>();
        v.dedup();
        v
    };
    assert_eq!(names(&w.scene), names(&w.doc.base), "{}", w.status);
    assert_eq!(names(&w.scene), ["paint", "glass"]);
    // What the renderer shades: the traced surfaces' materials, seen through the scene.
    let [fw, fh] = w.film_size;
    let frame = w.camera.frame(fw, fh);
    let mut seen = std::collections::BTreeSet::new();
    for k in 0..400 {
        let ray = frame.ray((k % 20) as f64 * fw as f64 / 20.0, (k / 20) as f64 * fh as f64 / 20.0);
        if let Some(hit) = w.trace.intersect(&ray) {
            seen.insert(w.scene.shading.material(w.trace.surface(&hit).material).name.clone());
        }
    }
    assert_eq!(seen.into_iter().collect::<Vec<_>>(), ["glass", "ground", "paint"]);
}
