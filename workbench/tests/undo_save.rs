//! Undo and redo, saving a scene file and opening it again, and the prompt before unsaved
//! edits are dropped, driven through egui_kittest's plain harness (no GPU, no display). The
//! images compared are the render session's converged films, bit for bit.

use std::path::{Path, PathBuf};
use std::time::Duration;

use egui::{Key, Modifiers, Role};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::DVec3;
use renderer::material::bsdf::Bsdf;
use renderer::scene::{ClipPlane, Light};
use workbench::gui::{AppCommand, Pending, Workbench};

mod common;
use common::{click, harness, idle, settle, small};

/// The converged film of what the workbench shows now: its size and its pixels as bits. The
/// side panels are hidden meanwhile, so that the film is the window's size whatever they hold.
fn image(h: &mut Harness<'_, Workbench>) -> (u32, u32, Vec<[u32; 3]>) {
    idle(h);
    let shown = (h.state().settings.show_scene_panel, h.state().settings.show_side_panel);
    (h.state_mut().settings.show_scene_panel, h.state_mut().settings.show_side_panel) = (false, false);
    h.run_steps(2);
    let image = converged(h);
    (h.state_mut().settings.show_scene_panel, h.state_mut().settings.show_side_panel) = shown;
    h.run_steps(2);
    image
}

fn converged(h: &mut Harness<'_, Workbench>) -> (u32, u32, Vec<[u32; 3]>) {
    let session = h.state().session.as_ref().expect("a session");
    let generation = session.generation();
    let film = session
        .wait_for(Duration::from_secs(120), |f| f.generation == generation && f.converged)
        .expect("the image converges");
    (film.width, film.height, film.pixels.iter().map(|p| p.to_array().map(f32::to_bits)).collect())
}

/// Asserts that two images are the same bit for bit (without printing every pixel).
fn same(a: &(u32, u32, Vec<[u32; 3]>), b: &(u32, u32, Vec<[u32; 3]>), what: &str) {
    let differ = a.2.iter().zip(&b.2).filter(|(p, q)| p != q).count();
    assert!(a == b, "{what}: {}x{} against {}x{}, {differ} pixels differ", a.0, a.1, b.0, b.1);
}

fn fixture(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("freeform-undo-save-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let teapot = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/teapot_newell_32patches_306verts.txt");
    std::fs::copy(teapot, dir.join("teapot.txt")).expect("the teapot");
    dir
}

#[test]
fn gui_undo_and_redo_of_a_material_edit_restore_the_image() {
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    h.get_by_label("ceramic (phong)").click();
    h.run_steps(3);
    let before = image(&mut h);
    assert!(h.query_by_label("default scene").is_some(), "no `*` before an edit");
    h.get_by_role_and_label(Role::Slider, "shininess").set_value_accesskit(3.0);
    h.run_steps(2);
    let edited = image(&mut h);
    assert_ne!(edited, before, "the edit shows");
    assert!(h.query_by_label("default scene*").is_some(), "the title marks the edit");
    click(&mut h, "Edit");
    assert!(h.query_by_label_contains("Undo edit ceramic").is_some(), "the Edit menu names the step");
    h.key_press(Key::Escape);
    h.run_steps(2);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(matches!(h.state().scene.shading.materials[0].bsdf, Bsdf::Phong { shininess: 80.0, .. }));
    same(&image(&mut h), &before, "undo restores the image bit for bit");
    assert!(h.query_by_label("default scene").is_some(), "back to the state opened: no `*`");
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.run_steps(2);
    same(&image(&mut h), &edited, "redo brings the edit back");
    // Ctrl+Y redoes too; a new edit clears what could be redone.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.run_steps(1);
    assert!(matches!(h.state().scene.shading.materials[0].bsdf, Bsdf::Phong { shininess: 3.0, .. }));
    // Geometry edits undo too: hiding the ground is built again, and so is its undo.
    click(&mut h, "show ground");
    settle(&mut h, "the ground to go", |w| w.job.is_none() && w.scene.triangles.is_empty());
    h.state_mut().apply([AppCommand::Undo]);
    settle(&mut h, "the ground back", |w| w.job.is_none() && w.scene.triangles.len() == 2);
    h.state_mut().apply([AppCommand::Undo]);
    same(&image(&mut h), &before, "undoing the hide and the edit");
}

#[test]
fn gui_a_slider_drag_is_one_undo_step() {
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    h.get_by_label("ceramic (phong)").click();
    h.run_steps(3);
    let r = h.get_by_role_and_label(Role::Slider, "shininess").rect();
    let start = egui::pos2(r.left() + 0.3 * r.width(), r.center().y);
    h.hover_at(start);
    h.step();
    h.drag_at(start);
    h.step();
    let mut values = Vec::new();
    for k in 1..=6 {
        h.hover_at(start + egui::vec2(10.0 * k as f32, 0.0));
        h.step();
        if let Bsdf::Phong { shininess, .. } = h.state().doc.materials[0].bsdf {
            values.push(shininess);
        }
    }
    h.drop_at(start + egui::vec2(60.0, 0.0));
    h.run_steps(2);
    values.dedup();
    assert!(values.len() >= 3, "the drag edited the material several times: {values:?}");
    // A second, separate edit of the same slider is a step of its own.
    h.get_by_role_and_label(Role::Slider, "shininess").set_value_accesskit(500.0);
    h.run_steps(2);
    h.state_mut().apply([AppCommand::Undo]);
    let after_drag = h.state().doc.materials[0].bsdf;
    assert!(matches!(after_drag, Bsdf::Phong { shininess, .. } if shininess == *values.last().unwrap_or(&0.0)));
    h.state_mut().apply([AppCommand::Undo]);
    assert!(matches!(h.state().doc.materials[0].bsdf, Bsdf::Phong { shininess: 80.0, .. }), "the drag was one step");
    assert!(h.state().history.undo_label().is_none());
}

#[test]
fn gui_a_saved_scene_reopens_to_a_bit_identical_render() {
    let dir = fixture("reopen");
    let scene = "[[material]]\nname = \"body\"\ndiffuse = [0.8, 0.1, 0.1]\n\
         [[object]]\nname = \"pot\"\nfile = \"teapot.txt\"\nmaterial = \"body\"\nrotate = [-90, 0, 0]\n\
         [[object]]\nname = \"floor\"\nplane = { size = 20 }\n\
         [[light]]\ndirection = [1, 2, 1]\nintensity = 0.8\n\
         [[variant]]\nname = \"blue\"\n[[variant.material]]\nname = \"body\"\ndiffuse = [0.1, 0.2, 0.8]\n";
    std::fs::write(dir.join("scene.toml"), scene).expect("write");
    let mut h = harness(Workbench::new(small(), Some(dir.join("scene.toml"))));
    idle(&mut h);
    assert_eq!(h.state().doc.parts[0].part.name, "pot", "{}", h.state().status);
    let plain = image(&mut h);
    // Every kind of edit: variant, material, light, cutting plane, placement, camera.
    let mut gold = h.state().doc.materials[1].clone();
    gold.bsdf = Bsdf::CarPaint {
        base: DVec3::new(0.7, 0.5, 0.1),
        flake: DVec3::splat(0.3),
        flake_shininess: 40.0,
        coat_ior: 1.45,
    };
    let light = Light::Directional { towards: DVec3::new(-1.0, 3.0, 0.5).normalize(), intensity: DVec3::splat(0.65) };
    let cut = ClipPlane { point: DVec3::new(0.3, 0.0, 0.0), normal: DVec3::X };
    h.state_mut().apply([
        AppCommand::SetVariant(Some(0)),
        AppCommand::SetMaterial(
            0,
            renderer::scene::Material { name: "default".into(), bsdf: Bsdf::lambert(DVec3::splat(0.3)), texture: None },
        ),
        AppCommand::SetLight(0, light),
        AppCommand::SetClipPlanes(vec![cut]),
        AppCommand::PlacePart { part: 0, rotate: DVec3::new(0.0, 30.0, 0.0), translate: DVec3::new(0.25, 0.0, -0.5) },
    ]);
    h.state_mut().apply([AppCommand::SetMaterial(1, gold)]);
    let mut cam = h.state().camera;
    cam.eye += DVec3::new(0.37, 0.5, -0.21);
    h.state_mut().apply([AppCommand::SetCamera(cam)]);
    let shown = image(&mut h);
    assert!(shown != plain, "the edits show");
    assert!(h.state().title().ends_with('*'));
    let saved = dir.join("saved").join("edited.toml");
    std::fs::create_dir_all(saved.parent().expect("a folder")).expect("dir");
    assert!(h.state_mut().save_to(saved.clone()), "{}", h.state().status);
    h.step();
    assert_eq!(h.state().title(), "edited.toml", "saved: no `*`, the title is the saved file");
    let text = std::fs::read_to_string(&saved).expect("written");
    assert!(text.contains("file = \"../teapot.txt\""), "object files relative to the new file:\n{text}");
    let state = h.state().doc.state();
    // Another file in between, then the saved one: the same document and the same image.
    h.state_mut().apply([AppCommand::DefaultScene]);
    h.step();
    assert_eq!(h.state().doc.title(), "default scene");
    h.state_mut().apply([AppCommand::Open(saved.clone())]);
    idle(&mut h);
    assert_eq!(h.state().doc.title(), "edited.toml", "{}", h.state().status);
    assert!(h.state().doc.state() == state, "the document as saved");
    assert_eq!(h.state().doc.variant, Some(0));
    assert_eq!(h.state().camera, cam);
    assert!(!h.state().title().ends_with('*'), "opened as saved: unmodified");
    same(&image(&mut h), &shown, "the saved scene renders bit for bit as it was shown");
    // The command line renders the saved scene with its edits too.
    let composed = workbench::load_scene(Some(&saved)).expect("loads");
    assert_eq!(composed.geometry, h.state().scene.geometry);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gui_the_default_scene_saves_and_reopens_to_the_same_image() {
    let dir = fixture("default");
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    h.state_mut().apply([AppCommand::SetPartVisible(1, false)]);
    let shown = image(&mut h);
    let saved = dir.join("default.toml");
    assert!(h.state_mut().save_to(saved.clone()), "{}", h.state().status);
    h.state_mut().apply([AppCommand::Open(saved)]);
    idle(&mut h);
    let names: Vec<&str> = h.state().doc.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["ceramic", "ground"], "{}", h.state().status);
    assert!(!h.state().doc.parts[1].visible);
    same(&image(&mut h), &shown, "the saved default scene");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gui_unsaved_edits_ask_before_they_are_dropped() {
    let dir = fixture("prompt");
    let mut h = harness(Workbench::new(small(), Some(dir.join("teapot.txt"))));
    idle(&mut h);
    let mut red = h.state().doc.materials[0].clone();
    red.bsdf = Bsdf::lambert(DVec3::new(0.9, 0.1, 0.1));
    h.state_mut().apply([AppCommand::SetMaterial(0, red.clone())]);
    // The default scene would drop the edit: the prompt asks; Cancel keeps it.
    h.step();
    click(&mut h, "File");
    click(&mut h, "Default scene");
    assert_eq!(h.state().prompt, Some(Pending::DefaultScene));
    assert!(h.query_by_label_contains("drops the edits of teapot.txt").is_some(), "the prompt shows");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(1);
    assert_eq!(h.state().doc.materials[0], red, "the prompt waits: no undo behind it");
    click(&mut h, "Cancel");
    assert_eq!(h.state().prompt, None);
    assert_eq!(h.state().doc.materials[0], red, "the edit stays");
    // Quitting asks too; Save writes the scene (Save as, here to a file chosen before) and quits.
    let saved = dir.join("teapot-edited.toml");
    assert!(h.state_mut().save_to(saved.clone()));
    h.state_mut()
        .apply([AppCommand::SetMaterial(0, renderer::scene::Material { bsdf: Bsdf::lambert(DVec3::Y), ..red })]);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Q);
    h.run_steps(2);
    assert_eq!(h.state().prompt, Some(Pending::Quit));
    assert!(!h.state().quitting);
    click(&mut h, "Save");
    assert!(h.state().quitting, "{}", h.state().status);
    let text = std::fs::read_to_string(&saved).expect("saved");
    assert!(text.contains("[[material]]\nname = \"default\""), "the material, edited:\n{text}");
    // Discard: another file opens and the edits are gone, unsaved.
    h.state_mut().quitting = false;
    h.state_mut().apply([AppCommand::SetClipPlanes(vec![ClipPlane { point: DVec3::ZERO, normal: DVec3::Y }])]);
    h.state_mut().apply([AppCommand::Open(saved.clone())]);
    h.run_steps(2);
    assert!(h.state().job.is_none(), "nothing opens before the answer");
    click(&mut h, "Discard");
    idle(&mut h);
    assert_eq!(h.state().doc.title(), "teapot-edited.toml", "{}", h.state().status);
    assert!(h.state().doc.clip_planes.is_empty(), "the unsaved cut is dropped");
    assert_eq!(h.state().doc.materials[0].bsdf, Bsdf::lambert(DVec3::Y), "the saved edit is there");
    // The window's close button asks too; Discard closes.
    h.state_mut().apply([AppCommand::SetClipPlanes(vec![ClipPlane { point: DVec3::ZERO, normal: DVec3::Z }])]);
    let root = h.input_mut().viewports.entry(egui::ViewportId::ROOT).or_default();
    root.events.push(egui::ViewportEvent::Close);
    h.step();
    assert_eq!(h.state().prompt, Some(Pending::Quit));
    if let Some(v) = h.input_mut().viewports.get_mut(&egui::ViewportId::ROOT) {
        v.events.clear();
    }
    h.run_steps(2);
    click(&mut h, "Discard");
    assert!(h.state().quitting);
    h.state_mut().quitting = false;
    // Without unsaved edits nothing asks.
    h.state_mut().apply([AppCommand::Undo]);
    h.state_mut().apply([AppCommand::DefaultScene]);
    assert_eq!(h.state().prompt, None);
    assert_eq!(h.state().doc.title(), "default scene");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gui_an_environment_map_and_its_edits_undo_and_save() {
    let dir = fixture("environment");
    let map = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/envmaps/studio.exr");
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    // A new map lights the scene on show: an edit, not another document (nothing asks).
    h.state_mut().apply([AppCommand::Open(map)]);
    idle(&mut h);
    assert!(h.state().doc.environment.is_some() && h.state().prompt.is_none(), "{}", h.state().status);
    h.state_mut().apply([
        AppCommand::Inspect(inspectors::Command::SetEnvironmentRotation(260f64.to_radians())),
        AppCommand::Inspect(inspectors::Command::SetLightSamples { n: 256, k: 4 }),
    ]);
    assert_eq!(h.state().history.undo_label(), Some("light samples"));
    let shown = image(&mut h);
    // Undo takes back the edits, then the map itself; redo brings all three back.
    h.state_mut().apply([AppCommand::Undo, AppCommand::Undo]);
    let env = h.state().doc.environment.as_ref().expect("the map");
    assert_eq!((env.map.rotation, env.samples), (0.0, small().environment_samples));
    h.state_mut().apply([AppCommand::Undo]);
    assert!(h.state().scene.shading.environment.is_none());
    h.state_mut().apply([AppCommand::Redo, AppCommand::Redo, AppCommand::Redo]);
    same(&image(&mut h), &shown, "redone");
    let saved = dir.join("lit.toml");
    assert!(h.state_mut().save_to(saved.clone()), "{}", h.state().status);
    let text = std::fs::read_to_string(&saved).expect("written");
    assert!(text.contains("rotation = 260.0") && text.contains("samples = 4"), "{text}");
    h.state_mut().apply([AppCommand::Open(saved)]);
    idle(&mut h);
    let env = h.state().doc.environment.as_ref().expect("the map, from the saved file");
    assert_eq!((env.map.rotation, env.samples), (260f64.to_radians(), 4));
    same(&image(&mut h), &shown, "the saved lit scene");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gui_a_model_opened_alone_saves_its_own_materials_and_placement() {
    let dir = fixture("model");
    let obj = "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nusemtl blue\nf 1 2 3 4\n";
    std::fs::write(dir.join("quad.obj"), obj).expect("write");
    std::fs::write(dir.join("quad.mtl"), "newmtl blue\nKd 0.1 0.1 0.9\n").expect("write");
    let mut h = harness(Workbench::new(small(), Some(dir.join("quad.obj"))));
    idle(&mut h);
    let blue = h.state().doc.materials.iter().position(|m| m.name == "blue").expect("the MTL's material");
    let mut red = h.state().doc.materials[blue].clone();
    red.bsdf = Bsdf::lambert(DVec3::new(0.8, 0.1, 0.1));
    h.state_mut().apply([
        AppCommand::SetMaterial(blue, red),
        AppCommand::PlacePart { part: 0, rotate: DVec3::new(0.0, 0.0, 15.0), translate: DVec3::new(0.2, 0.0, 0.0) },
    ]);
    let shown = image(&mut h);
    let saved = dir.join("quad.toml");
    assert!(h.state_mut().save_to(saved.clone()), "{}", h.state().status);
    let text = std::fs::read_to_string(&saved).expect("written");
    assert!(text.contains("[[model_material]]") && text.contains("file = \"quad.obj\""), "{text}");
    h.state_mut().apply([AppCommand::Open(saved)]);
    idle(&mut h);
    assert!(h.state().doc.warnings.is_empty(), "{:?}", h.state().doc.warnings);
    assert!(h.state().doc.parts[0].is_moved(), "the placement, saved");
    same(&image(&mut h), &shown, "the saved model");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_scenes_save_and_read_back_the_same() {
    let dir = fixture("shipped");
    // A small generated BTF stands for scenes/btf_interior.toml (whose BTFs take 40 s to make).
    let btf = "[[material]]\nname = \"hide\"\nkind = \"btf\"\nbtf = \"leather\"\nbtf_size = 2\nbtf_scale = 3\n\
               btf_rotation = 30\nbtf_scheme = \"barycentric\"\n[[object]]\nfile = \"teapot.txt\"\nmaterial = \"hide\"\n";
    std::fs::write(dir.join("btf.toml"), btf).expect("write");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let shipped =
        ["data/scenes/hole_plate.toml", "data/scenes/sunglasses_glass.toml", "data/scenes/teapot_car_paint.toml"];
    let shipped = shipped.into_iter().chain(["scenes/exterior.toml", "scenes/interior.toml"]).map(|n| root.join(n));
    std::fs::create_dir_all(dir.join("saved")).expect("dir");
    for path in shipped.chain([dir.join("btf.toml")]) {
        let name = path.display().to_string();
        let opts = import::LoadOptions { cache_dir: import::cache::default_dir(), ..Default::default() };
        let loaded = import::load_with(&path, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut doc = workbench::gui::doc::Document::new(loaded.scene, Some(path.clone()), Vec::new());
        doc.apply_saved(loaded.scene_file.as_ref().expect("a scene file"));
        let camera = renderer::render::scene_camera(&doc.base);
        let to = dir.join("saved").join(path.file_name().expect("a name"));
        doc.save(&to, camera, None, (0.0, "auto")).unwrap_or_else(|e| panic!("{name}: {e}"));
        let back = import::load_with(&to, &opts).unwrap_or_else(|e| panic!("{name} saved: {e}"));
        assert!(back.scene.geometry == doc.base.geometry, "{name}: the same geometry");
        assert!(back.scene.shading == doc.base.shading, "{name}: the same shading");
        assert_eq!(back.scene.camera, Some(camera), "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gui_save_as_without_a_file_dialog_proposes_a_file_beside_the_model_in_the_browser() {
    if std::env::var_os("DISPLAY").is_some() || std::env::var_os("WAYLAND_DISPLAY").is_some() {
        // A desktop might show a real dialog, which no one would answer.
        eprintln!("skipped: a display is set, so a file dialog could open");
        return;
    }
    let dir = fixture("save-as");
    let mut h = harness(Workbench::new(small(), Some(dir.join("teapot.txt"))));
    idle(&mut h);
    h.state_mut().apply([AppCommand::SetClipPlanes(vec![ClipPlane { point: DVec3::ZERO, normal: DVec3::Y }])]);
    // Save has nowhere to write yet (a model, not a scene file): it asks, as Save as does.
    let camera = h.state().camera;
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    // No dialog shows: the built-in browser proposes the next free name beside the model.
    settle(&mut h, "the built-in browser", |w| w.browser.is_some());
    h.run_steps(2);
    assert_eq!(h.state().camera, camera, "Ctrl+S is no fly key");
    let to = dir.join("teapot-saved-001.toml");
    assert_eq!(h.state().browser.as_ref().map(|b| b.path.clone()), Some(to.display().to_string()));
    h.key_press(Key::Enter);
    h.run_steps(2);
    let status = h.state().status.clone();
    assert!(status.starts_with("saved") && status.contains("teapot-saved-001.toml"), "{status}");
    assert!(to.is_file() && !h.state().title().ends_with('*'));
    // Saved once, Save writes there again without asking.
    h.state_mut().apply([AppCommand::SetClipPlanes(Vec::new())]);
    h.state_mut().apply([AppCommand::Save]);
    assert!(!h.state().title().ends_with('*'), "{}", h.state().status);
    assert!(!std::fs::read_to_string(&to).expect("saved").contains("[[clip]]"));
    let _ = std::fs::remove_dir_all(&dir);
}
