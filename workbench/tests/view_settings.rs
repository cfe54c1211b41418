//! Settings that belong to a scene stay with it (issue 18, item 7): a scene file's `[view]`
//! exposure and tone mapping are taken on opening, any other file opens at 0 EV and auto, a
//! view other than the default shows in the status bar (a click resets it), and a saved scene
//! keeps it.

use std::path::Path;
use std::time::Duration;

mod common;

use common::{harness, idle, small};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use workbench::gui::{Settings, Tone, Workbench};

#[test]
fn a_scenes_exposure_and_tone_come_and_go_with_it() {
    let teapot = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/teapot_newell_32patches_306verts.txt");
    let dir = std::env::temp_dir().join(format!("freeform-view-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let object = format!("[[object]]\nfile = \"{}\"\n", teapot.display().to_string().replace('\\', "/"));
    std::fs::write(dir.join("dark.toml"), format!("[view]\nexposure = -2.5\ntone = \"filmic\"\n\n{object}"))
        .expect("scene");
    std::fs::write(dir.join("plain.toml"), &object).expect("scene");
    std::fs::write(dir.join("bad.toml"), format!("[view]\ntone = \"sepia\"\n\n{object}")).expect("scene");

    let settings = Settings { samples_per_pixel: 1, exposure_ev: 3.0, ..small() };
    let mut h = harness(Workbench::new(settings, Some(dir.join("dark.toml"))));
    idle(&mut h);
    h.run_steps(2);
    assert_eq!((h.state().settings.exposure_ev, h.state().settings.tone), (-2.5, Tone::Filmic));
    assert!(h.query_by_label("-2.5 EV, filmic").is_some(), "the status bar says so");

    // Saved, the view goes with the scene.
    let saved = dir.join("saved.toml");
    assert!(h.state_mut().save_to(saved.clone()), "{}", h.state().status);
    let text = std::fs::read_to_string(&saved).expect("saved");
    assert!(
        text.contains("[view]") && text.contains("exposure = -2.5") && text.contains("tone = \"filmic\""),
        "{text}"
    );

    // Another file: its own view, the default.
    h.state_mut().open(dir.join("plain.toml"));
    idle(&mut h);
    h.run_steps(2);
    assert_eq!((h.state().settings.exposure_ev, h.state().settings.tone), (0.0, Tone::Auto));
    assert!(h.query_by_label_contains(" EV, ").is_none(), "the default view needs no note");

    // The saved one again; then the note resets it.
    h.state_mut().open(saved);
    idle(&mut h);
    h.run_steps(2);
    assert_eq!(h.state().settings.exposure_ev, -2.5);
    h.get_by_label("-2.5 EV, filmic").click();
    h.run_steps(2);
    assert_eq!((h.state().settings.exposure_ev, h.state().settings.tone), (0.0, Tone::Auto));

    // A tone the reader does not know is an error naming the line.
    h.state_mut().open(dir.join("bad.toml"));
    idle(&mut h);
    let s = &h.state().status;
    assert!(s.contains("bad.toml:2") && s.contains("sepia"), "{s}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The default scene with the Environment tab on show.
fn environment_tab() -> Harness<'static, Workbench> {
    let mut h = harness(Workbench::new(Settings { samples_per_pixel: 1, ..small() }, None));
    h.step();
    h.state_mut().side_tab = workbench::gui::SideTab::Environment;
    h.run_steps(2);
    h
}

fn open_map(h: &mut Harness<'_, Workbench>) {
    h.state_mut().open(Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/envmaps/studio.exr"));
    idle(h);
    h.run_steps(2);
}

#[test]
fn the_environment_tab_turns_and_scales_the_map_and_both_undo() {
    use egui::Role;
    use workbench::gui::AppCommand;
    let mut h = environment_tab();
    assert!(h.query_by_label("Open environment map...").is_some(), "no map yet: the tab offers one");
    open_map(&mut h);
    let env = |h: &Harness<'_, Workbench>| {
        h.state().scene.shading.environment.as_ref().map(|e| (e.map.rotation, e.map.intensity))
    };
    assert_eq!(env(&h), Some((0.0, 1.0)), "{}", h.state().status);
    h.get_by_role_and_label(Role::Slider, "rotation about +y").set_value_accesskit(270.0);
    h.run_steps(2);
    h.get_by_role_and_label(Role::Slider, "intensity").set_value_accesskit(2.5);
    h.run_steps(2);
    let (r, k) = env(&h).expect("a map");
    assert!((r - 270f64.to_radians()).abs() < 1e-9 && k == 2.5, "{r} {k}");
    h.state_mut().apply([AppCommand::Undo]);
    assert_eq!(env(&h).map(|e| e.1), Some(1.0), "the intensity undoes");
    h.state_mut().apply([AppCommand::Undo]);
    assert_eq!(env(&h).map(|e| e.0), Some(0.0), "then the rotation");
}

#[test]
fn the_map_can_be_hidden_behind_the_scene_and_still_light_it() {
    use workbench::gui::AppCommand;
    let mut h = environment_tab();
    open_map(&mut h);
    let converged = |h: &mut Harness<'_, Workbench>| {
        let s = h.state().session.as_ref().expect("a session");
        let g = s.generation();
        s.wait_for(Duration::from_secs(60), |f| f.generation == g && f.converged).expect("converges")
    };
    let shown = converged(&mut h);
    h.get_by_label("shown behind the scene").click();
    h.run_steps(2);
    assert_eq!(h.state().scene.shading.environment.as_ref().map(|e| e.visible), Some(false));
    let hidden = converged(&mut h);
    let background = h.state().scene.shading.background.as_vec3();
    let (mut bg, mut lit_same) = (0, true);
    for ((a, b), aux) in shown.pixels.iter().zip(&hidden.pixels).zip(&hidden.aux) {
        if aux.depth.is_infinite() {
            assert!((*b - background).length() < 1e-6, "a miss shows the background colour: {b}");
            bg += 1;
        } else {
            lit_same &= (*a - *b).length() <= 1e-5 * a.length().max(1.0);
        }
    }
    assert!(bg > 0 && lit_same, "misses show the background ({bg}); surfaces are lit as before");
    h.state_mut().apply([AppCommand::Undo]);
    assert_eq!(h.state().scene.shading.environment.as_ref().map(|e| e.visible), Some(true), "undoes");
}
