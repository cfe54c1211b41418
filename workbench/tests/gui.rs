//! The workbench's panels and viewport driven through egui_kittest's plain harness (no GPU, no
//! display): widgets are found by label, clicked and dragged, and the app's state and what it
//! sent to the render session are asserted.

use std::path::{Path, PathBuf};
use std::time::Duration;

use egui::{Key, Role};
use egui_kittest::kittest::Queryable;
use glam::DVec3;
use renderer::material::bsdf::Bsdf;
use workbench::gui::{AppCommand, Settings, Workbench};

mod common;
use common::{click, harness, idle, settle, small};

fn fixture(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("freeform-gui-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    for (f, text) in files {
        std::fs::write(dir.join(f), text).expect("write fixture");
    }
    dir
}

fn teapot() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data/models/teapot_newell_32patches_306verts.txt")
        .display()
        .to_string()
        .replace('\\', "/")
}

#[test]
fn gui_scene_panel_hides_and_moves_parts_and_cuts() {
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    assert_eq!(h.state().scene.patches.len(), 32);
    assert_eq!(h.state().scene.triangles.len(), 2);
    // Hide the ground: the scene is built again off the UI thread, without its triangles.
    click(&mut h, "show ground");
    assert!(!h.state().doc.parts[1].visible);
    settle(&mut h, "the ground to go", |w| w.scene.triangles.is_empty());
    assert_eq!(h.state().scene.patches.len(), 32);
    // Select the teapot and move it 1.5 along x.
    click(&mut h, "teapot");
    assert_eq!(h.state().selected_part, Some(0));
    let before = h.state().scene.patches[0].patch.control_net()[0];
    h.get_all_by_role(Role::SpinButton).next().expect("the translate x field").set_value_accesskit(1.5);
    h.step();
    assert_eq!(h.state().doc.parts[0].translate, DVec3::new(1.5, 0.0, 0.0));
    settle(&mut h, "the teapot to move", |w| w.scene.patches[0].patch.control_net()[0] != before);
    let moved = (h.state().scene.patches[0].patch.control_net()[0] - before).truncate();
    assert!((moved - DVec3::new(1.5, 0.0, 0.0)).length() < 1e-12, "{moved}");
    // Assign the ground's material to the whole teapot: a shading edit, the built geometry kept.
    let trace = h.state().trace.clone();
    h.get_by_role_and_label(Role::ComboBox, "material").click();
    h.run_steps(3);
    // (The part named "ground" in the panel, then the material in the popup.)
    h.get_all_by_role_and_label(Role::Button, "ground").last().expect("the ground material").click();
    h.run_steps(3);
    assert_eq!(h.state().doc.parts[0].material, Some(1));
    let s = &h.state().scene;
    assert!(s.patches.iter().all(|p| s.shading.material_index(p.material) == 1));
    assert!(std::sync::Arc::ptr_eq(&h.state().trace, &trace), "assigning a material keeps the built geometry");
    // A cutting plane: added through the centre, flipped, removed; each sent at once.
    let sent = h.state().scenes_sent;
    click(&mut h, "Add Y plane");
    assert_eq!(h.state().scene.shading.clip_planes.len(), 1);
    assert_eq!(h.state().scene.shading.clip_planes[0].normal, DVec3::Y);
    click(&mut h, "Flip");
    assert_eq!(h.state().scene.shading.clip_planes[0].normal, -DVec3::Y);
    click(&mut h, "Remove");
    assert!(h.state().scene.shading.clip_planes.is_empty());
    assert_eq!(h.state().scenes_sent, sent + 3);
}

#[test]
fn gui_variants_switch_live_from_the_scene_file() {
    let text = format!(
        "[[material]]\nname = \"body\"\ndiffuse = [0.8, 0.1, 0.1]\n\
         [[object]]\nname = \"pot\"\nfile = \"{}\"\nmaterial = \"body\"\n\
         [[variant]]\nname = \"blue\"\n[[variant.material]]\nname = \"body\"\ndiffuse = [0.1, 0.2, 0.8]\n",
        teapot()
    );
    let dir = fixture("variants", &[("scene.toml", &text)]);
    let mut h = harness(Workbench::new(small(), Some(dir.join("scene.toml"))));
    idle(&mut h);
    assert_eq!(h.state().doc.parts[0].part.name, "pot", "{}", h.state().status);
    h.get_by_role_and_label(Role::ComboBox, "variant").click();
    h.run_steps(3);
    click(&mut h, "blue");
    assert_eq!(h.state().doc.variant, Some(0));
    assert_eq!(h.state().scene.shading.materials[1].bsdf.diffuse(), DVec3::new(0.1, 0.2, 0.8));
    assert_eq!(h.state().settings.recent.len(), 1, "the scene is a recent file");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gui_material_panel_edits_re_render_at_once() {
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    h.get_by_label("ceramic (phong)").click();
    h.run_steps(10);
    let (sent, trace) = (h.state().scenes_sent, h.state().trace.clone());
    h.get_by_role_and_label(Role::Slider, "shininess").set_value_accesskit(200.0);
    h.step();
    assert!(matches!(h.state().scene.shading.materials[0].bsdf, Bsdf::Phong { shininess: 200.0, .. }));
    assert_eq!(h.state().scenes_sent, sent + 1);
    // Switch the kind to car paint: the base keeps the diffuse colour.
    let diffuse = h.state().scene.shading.materials[0].bsdf.diffuse();
    h.get_by_role_and_label(Role::ComboBox, "kind").click();
    h.run_steps(3);
    click(&mut h, "car paint");
    let m = &h.state().scene.shading.materials[0];
    assert!(matches!(m.bsdf, Bsdf::CarPaint { base, .. } if base == diffuse), "{:?}", m.bsdf);
    assert!(std::sync::Arc::ptr_eq(&h.state().trace, &trace), "material edits keep the built geometry");
}

#[test]
fn gui_a_material_edited_while_the_geometry_rebuilds_is_rendered() {
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    // Hiding the ground starts a rebuild; the edit comes before its result is taken (which
    // only happens in a frame), so the rebuilt scene must take the shading as it is then.
    h.state_mut().apply([AppCommand::SetPartVisible(1, false)]);
    assert!(h.state().job.is_some(), "the rebuild runs");
    let mut red = h.state().doc.materials[0].clone();
    red.bsdf = Bsdf::lambert(DVec3::new(0.9, 0.05, 0.05));
    h.state_mut().apply([AppCommand::SetMaterial(0, red.clone())]);
    idle(&mut h);
    assert!(h.state().scene.triangles.is_empty(), "the rebuilt scene is on show");
    assert_eq!(h.state().scene.shading.materials[0], red);
    // And the session renders it: the teapot's pixels are red.
    let session = h.state().session.as_ref().expect("a session");
    let generation = session.generation();
    let film = session
        .wait_for(Duration::from_secs(60), |f| f.generation == generation && f.converged)
        .expect("the image converges");
    let pot: Vec<_> = film.pixels.iter().zip(&film.aux).filter(|(_, a)| a.material == 0).map(|(p, _)| *p).collect();
    assert!(!pot.is_empty(), "the teapot is in view");
    let mean = pot.iter().sum::<glam::Vec3>() / pot.len() as f32;
    assert!(mean.x > 4.0 * mean.z && mean.x > 4.0 * mean.y, "the teapot renders red: {mean}");
}

#[test]
fn gui_viewport_keys_drag_and_pick() {
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    let c0 = h.state().camera;
    let r = h.state().viewport_rect;
    assert!(r.width() > 100.0 && r.height() > 100.0, "{r:?}");
    // W flies forward along the view while held.
    h.key_down(Key::W);
    for _ in 0..5 {
        h.step();
    }
    h.key_up(Key::W);
    h.step();
    let c1 = h.state().camera;
    let fwd = (c0.target - c0.eye).normalize();
    let d = c1.eye - c0.eye;
    assert!(d.length() > 0.0 && d.normalize().dot(fwd) > 0.999, "moved {d}");
    // A left drag orbits about the target.
    let p = r.center();
    h.hover_at(p);
    h.step();
    h.drag_at(p);
    h.step();
    for k in 1..=5 {
        h.hover_at(p + egui::vec2(12.0 * k as f32, 0.0));
        h.step();
    }
    h.drop_at(p + egui::vec2(60.0, 0.0));
    h.step();
    let c2 = h.state().camera;
    assert_eq!(c2.target, c1.target);
    assert!(((c2.eye - c2.target).length() - (c1.eye - c1.target).length()).abs() < 1e-9);
    assert!((c2.eye - c1.eye).length() > 1e-3, "the drag orbits");
    // F frames all: the whole scene in view, looking the same way.
    h.key_press(Key::F);
    h.step();
    let c3 = h.state().camera;
    let b = h.state().scene.bounds();
    assert!((c3.target - b.center()).length() < 1e-9);
    // A click on the teapot picks a patch for the inspector.
    click(&mut h, "show ground"); // hide the ground so the centre is the pot
    settle(&mut h, "the ground to go", |w| w.scene.triangles.is_empty());
    h.key_press(Key::F);
    h.step();
    let c = h.state().viewport_rect.center();
    h.hover_at(c);
    h.step();
    h.drag_at(c);
    h.step();
    h.drop_at(c);
    h.step();
    let pick = h.state().pick.as_ref().expect("the click picked something");
    assert!(pick.patch().is_some_and(|p| p.patch < 32), "{}", h.state().status);
}

#[test]
fn gui_file_load_errors_leave_the_scene_and_say_why() {
    let dir = fixture("bad", &[("broken.igs", "this is not an IGES file\n"), ("bad.toml", "[[object]]\nplane = 3\n")]);
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    for (name, want) in [("broken.igs", "broken.igs"), ("bad.toml", "bad.toml:2"), ("missing.obj", "missing.obj")] {
        h.state_mut().open(dir.join(name));
        h.step();
        idle(&mut h);
        let s = &h.state().status;
        assert!(s.contains("failed") && s.contains(want), "{name}: {s}");
        assert_eq!(h.state().doc.title(), "default scene");
        assert_eq!(h.state().scene.patches.len(), 32);
    }
    assert!(h.state().settings.recent.is_empty(), "failed files are not recent");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gui_screenshot_waits_for_convergence_and_writes_png_and_exr() {
    let dir = fixture("shot", &[]);
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    for name in ["shot.png", "shot.exr"] {
        h.state_mut().request_screenshot(dir.join(name));
        settle(&mut h, "the screenshot", |w| w.screenshot.is_none());
        assert!(h.state().status.starts_with("wrote"), "{}", h.state().status);
    }
    let png = image::open(dir.join("shot.png")).expect("the PNG reads back").to_rgb8();
    let [w, hgt] = h.state().film_size;
    assert_eq!(png.dimensions(), (w, hgt));
    // The teapot and the ground, not one flat colour.
    let first = png.get_pixel(0, 0);
    assert!(png.pixels().any(|p| p != first));
    assert!(std::fs::metadata(dir.join("shot.exr")).is_ok_and(|m| m.len() > 0));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A file dropped on the window, as eframe hands it over.
#[derive(Debug)]
struct Dropped(PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../data").join(rel)
}

#[test]
fn gui_dropped_models_and_maps_open_and_a_long_import_can_be_cancelled() {
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    h.input_mut().dropped_files.push(std::sync::Arc::new(Dropped(PathBuf::from(teapot()))));
    h.step();
    idle(&mut h);
    assert_eq!(h.state().doc.title(), "teapot_newell_32patches_306verts.txt", "{}", h.state().status);
    assert!(h.state().scene.triangles.is_empty() && h.state().scene.patches.len() == 32);
    // An environment map lights the current scene.
    h.input_mut().dropped_files.push(std::sync::Arc::new(Dropped(data("envmaps/studio.exr"))));
    h.step();
    idle(&mut h);
    assert!(h.state().scene.shading.environment.is_some(), "{}", h.state().status);
    assert_eq!(h.state().doc.title(), "teapot_newell_32patches_306verts.txt");
    // The light-sample inspector shows the map's samples; its commands reach the scene.
    click(&mut h, "Light samples");
    assert!(h.state().light_view.canvas.is_some(), "the map is drawn");
    h.state_mut().apply([AppCommand::Inspect(inspectors::Command::SetLightSamples { n: 256, k: 4 })]);
    assert_eq!(h.state().scene.shading.environment.as_ref().map(|e| e.samples), Some(4));
    // Cancel while the impeller converts: the UI carries on with the scene it had.
    h.state_mut().open(data("models/iges/impeller.igs"));
    h.step();
    click(&mut h, "Cancel");
    assert!(h.state().job.is_none());
    assert!(h.state().status.starts_with("cancelled"), "{}", h.state().status);
    for _ in 0..20 {
        h.step();
    }
    assert_eq!(h.state().doc.title(), "teapot_newell_32patches_306verts.txt");
}

#[test]
fn gui_interleaved_sampling_and_edge_rays_reach_the_session() {
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    assert_eq!(h.state().session_settings().interleave, 0);
    click(&mut h, "View");
    click(&mut h, "5x5 + filter");
    assert_eq!(h.state().settings.interleave, 5);
    let s = h.state().session_settings();
    assert_eq!((s.interleave, s.edge_rays), (5, 2));
    // A settings file's unusable values fall back to what the session takes.
    let bad = Settings { interleave: 4, edge_rays: 99, ..small() };
    let s = Workbench::new(bad, None).session_settings();
    assert_eq!((s.interleave, s.edge_rays), (0, renderer::interleave::MAX_EDGE_RAYS));
}

#[test]
fn gui_iges_models_open_exact_and_switch_to_the_papers_bicubics() {
    let knob = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/occ/knob.igs");
    let mut h = harness(Workbench::new(small(), Some(knob)));
    settle(&mut h, "the knob, exact", |w| w.job.is_none() && w.scene.patches.len() == 32);
    assert!(h.state().scene.patches.iter().all(|p| p.patch.is_rational()));
    click(&mut h, "View");
    click(&mut h, "bicubic (the paper's)");
    assert_eq!(h.state().settings.bicubic, Some(1e-6));
    settle(&mut h, "the knob as bicubics", |w| {
        w.job.is_none() && w.scene.patches.len() > 32 && w.scene.patches.iter().all(|p| p.patch.as_bicubic().is_some())
    });
    if h.query_by_label("exact").is_none() {
        click(&mut h, "View"); // the menu closed with the model's reopening
    }
    click(&mut h, "exact");
    assert_eq!(h.state().settings.bicubic, None);
    settle(&mut h, "the knob, exact again", |w| w.job.is_none() && w.scene.patches.len() == 32);
    // A settings file's unusable tolerance falls back to exact.
    let bad = Settings { bicubic: Some(f64::NAN), ..small() };
    assert_eq!(bad.load_options().conversion, import::iges::Conversion::Exact);
}

#[test]
fn gui_camera_menu_gives_standard_views_the_scene_camera_and_the_field_of_view() {
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    let scene_cam = h.state().camera;
    click(&mut h, "Camera");
    click(&mut h, "Top");
    let c = h.state().camera;
    let d = (c.eye - c.target).normalize();
    assert!(d.y > 1.0 - 1e-9, "looking down: {d}");
    assert_eq!(c.target, h.state().trace.bounds.center());
    // The menu stays open (its fields can be typed into); the field of view slider widens the
    // view, the eye stays.
    h.get_by_role_and_label(Role::Slider, "vertical field of view").set_value_accesskit(60.0);
    h.run_steps(3);
    assert_eq!((h.state().camera.fov_y, h.state().camera.eye), (60.0, c.eye));
    // Frame the selected teapot, then back to the scene's camera.
    h.state_mut().apply([AppCommand::SelectPart(Some(0)), AppCommand::FrameSelection]);
    let pot = h.state().doc.parts[0].bounds(&h.state().doc.base);
    assert_eq!(h.state().camera.target, pot.center());
    h.state_mut().apply([AppCommand::SceneCamera]);
    let back = h.state().camera;
    assert!((back.eye - scene_cam.eye).length() < 1e-9 * scene_cam.eye.length().max(1.0), "{back:?} {scene_cam:?}");
}

#[test]
fn gui_the_status_bar_shows_a_frame_rate_only_while_rendering() {
    // Samples enough that the first frame comes long before the image converges.
    let mut h = harness(Workbench::new(Settings { samples_per_pixel: 256, ..small() }, None));
    h.step();
    assert!(h.query_by_label_contains(" fps (").is_some(), "rendering: the window's frame rate shows");
    let session = h.state().session.as_ref().expect("a session");
    let generation = session.generation();
    session.wait_for(Duration::from_secs(120), |f| f.generation == generation && f.converged).expect("converges");
    settle(&mut h, "the converged stats", |w| w.session.as_ref().is_some_and(|s| s.stats().converged));
    h.step();
    assert!(h.query_by_label_contains(" fps (").is_none(), "idle: no stale frame rate");
    assert!(h.query_by_label_contains("converged in").is_some());
}

#[test]
fn gui_a_file_that_fails_to_open_keeps_the_scene_and_the_messages_tab_says_why_in_full() {
    let dir = fixture("bad-open", &[]);
    let text = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/iges/bladex_root.iges"))
        .expect("the model");
    let bad = dir.join("truncated.igs");
    std::fs::write(&bad, &text[..5000]).expect("write");
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    let (trace, title) = (h.state().trace.clone(), h.state().doc.title());
    h.state_mut().apply([AppCommand::Open(bad)]);
    idle(&mut h);
    h.step();
    assert!(std::sync::Arc::ptr_eq(&h.state().trace, &trace) && h.state().doc.title() == title, "the scene stays");
    click(&mut h, "Messages");
    let full = "truncated.igs:62: truncated file: the last record is 59 columns long";
    // In the status bar (cut at the window's edge) and, whole, in the log and a toast.
    assert_eq!(h.query_all_by_label_contains(full).count(), 3, "status: {}", h.state().status);
    assert!(h.query_all_by_label_contains(" UTC  opening ").count() >= 1, "the failure, logged with its time");
    let _ = std::fs::remove_dir_all(&dir);
}
