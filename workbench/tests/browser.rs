//! The built-in file browser (where rfd shows no dialog) and the notifications, through
//! egui_kittest.

use std::path::{Path, PathBuf};
use std::time::Instant;

use egui::{Key, Role};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use workbench::gui::dialogs::DialogKind;
use workbench::gui::notify::Level;
use workbench::gui::{AppCommand, SideTab, Workbench};

mod common;
use common::{click, harness, idle, settle, small};

fn fixture(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("freeform-browser-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("models")).expect("temp dir");
    let teapot = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/teapot_newell_32patches_306verts.txt");
    for f in ["models/a.txt", "models/b.txt"] {
        std::fs::copy(&teapot, dir.join(f)).expect("copy the teapot");
    }
    std::fs::write(dir.join("notes.md"), "not a model").expect("write");
    dir
}

/// File > Open: with no display rfd shows no dialog and the built-in browser opens in its
/// place; with one (a real dialog could open) the browser is asked for directly.
fn open_browser(h: &mut Harness<'_, Workbench>, kind: DialogKind) {
    let no_display = std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none();
    if no_display && kind == DialogKind::Open {
        click(h, "File");
        click(h, "Open…");
        settle(h, "the built-in browser", |w| w.browser.is_some());
        // A new window shows from its second frame.
        h.run_steps(2);
        assert!(h.state().status.contains("built-in file browser"), "{}", h.state().status);
    } else {
        h.state_mut().apply([AppCommand::Browse(kind)]);
        h.run_steps(2);
    }
    assert_eq!(h.state().browser.as_ref().map(|b| b.kind), Some(kind));
}

fn type_path(h: &mut Harness<'_, Workbench>, text: &str) {
    let field = h.get_by_role_and_label(Role::TextInput, "path");
    field.focus();
    h.step();
    h.get_by_role_and_label(Role::TextInput, "path").type_text(text);
    h.step();
    h.key_press(Key::Enter);
    h.run_steps(2);
}

#[test]
fn gui_files_open_through_the_built_in_browser_typed_or_clicked() {
    let dir = fixture("open");
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    open_browser(&mut h, DialogKind::Open);
    // A path that is not there: the browser stays and says so.
    type_path(&mut h, &dir.join("nothing.txt").display().to_string());
    assert!(h.state().browser.is_some());
    assert!(h.query_by_label_contains("nothing.txt: no such file").is_some());
    // A folder typed is entered; the listing has folders and the kinds opened, nothing else.
    h.state_mut().browser.as_mut().expect("the browser").path.clear();
    type_path(&mut h, &dir.display().to_string());
    let b = h.state().browser.as_ref().expect("still open on the folder");
    assert_eq!(b.listing(), ["models/"]);
    assert!(b.path.is_empty());
    // Typed, relative to the folder listed.
    type_path(&mut h, "models/a.txt");
    assert!(h.state().browser.is_none(), "the browser closes on a file");
    idle(&mut h);
    assert_eq!(h.state().doc.path.as_deref(), Some(dir.join("models/a.txt").as_path()));
    assert_eq!(h.state().scene.patches.len(), 32);

    // Clicked: the browser opens in the last file's folder, with it among the recent files.
    open_browser(&mut h, DialogKind::Open);
    assert_eq!(h.state().browser.as_ref().expect("open").listing(), ["a.txt", "b.txt"]);
    click(&mut h, "..");
    assert_eq!(h.state().browser.as_ref().expect("open").listing(), ["models/"]);
    click(&mut h, "models/");
    click(&mut h, "b.txt");
    assert_eq!(h.state().browser.as_ref().expect("open").path, "b.txt");
    click(&mut h, "Open");
    idle(&mut h);
    assert_eq!(h.state().doc.path.as_deref(), Some(dir.join("models/b.txt").as_path()));
    // Recent files are offered, and Cancel (or Escape) closes with nothing opened.
    open_browser(&mut h, DialogKind::Open);
    let a = std::fs::canonicalize(dir.join("models/a.txt")).expect("a.txt");
    click(&mut h, &a.display().to_string());
    assert_eq!(h.state().browser.as_ref().expect("open").path, a.display().to_string());
    click(&mut h, "Cancel");
    assert!(h.state().browser.is_none());
    assert_eq!(h.state().status, "no file chosen");
    assert_eq!(h.state().doc.path.as_deref(), Some(dir.join("models/b.txt").as_path()));
    open_browser(&mut h, DialogKind::Open);
    h.key_press(Key::Escape);
    h.run_steps(2);
    assert!(h.state().browser.is_none(), "Escape cancels");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gui_the_browser_picks_screenshot_and_save_as_paths() {
    let dir = fixture("save");
    let mut h = harness(Workbench::new(small(), Some(dir.join("models/a.txt"))));
    idle(&mut h);
    // The screenshot's field proposes the next free numbered file.
    open_browser(&mut h, DialogKind::Screenshot);
    let proposed = h.state().browser.as_ref().expect("open").path.clone();
    assert!(proposed.contains("freeform-") && proposed.ends_with(".png"), "{proposed}");
    // A name with no extension gets .png; a folder that does not exist is refused.
    h.state_mut().browser.as_mut().expect("open").path = dir.join("no/such/shot").display().to_string();
    click(&mut h, "Save");
    assert!(h.query_by_label_contains("the folder does not exist").is_some());
    h.state_mut().browser.as_mut().expect("open").path = dir.join("shot").display().to_string();
    click(&mut h, "Save");
    assert!(h.state().browser.is_none());
    settle(&mut h, "the screenshot", |w| w.screenshot.is_none());
    assert!(h.state().status.starts_with(&format!("wrote {}", dir.join("shot.png").display())));
    assert!(dir.join("shot.png").is_file(), "{}", h.state().status);
    // Save as proposes NAME-saved-NNN.toml beside the model, and writes it.
    open_browser(&mut h, DialogKind::SaveScene);
    let to = dir.join("models/a-saved-001.toml");
    assert_eq!(h.state().browser.as_ref().expect("open").path, to.display().to_string());
    click(&mut h, "Save");
    assert!(to.is_file(), "{}", h.state().status);
    assert!(h.state().status.starts_with("saved"), "{}", h.state().status);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gui_a_bad_file_shows_a_notification_and_keeps_the_scene() {
    let dir = fixture("bad");
    let text = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/iges/bladex_root.iges"))
        .expect("the model");
    std::fs::write(dir.join("truncated.igs"), &text[..5000]).expect("write");
    let mut h = harness(Workbench::new(small(), None));
    h.step();
    let (trace, title) = (h.state().trace.clone(), h.state().doc.title());
    open_browser(&mut h, DialogKind::Open);
    type_path(&mut h, &dir.join("truncated.igs").display().to_string());
    idle(&mut h);
    h.run_steps(2);
    assert!(std::sync::Arc::ptr_eq(&h.state().trace, &trace) && h.state().doc.title() == title, "the scene stays");
    let toasts = &h.state().toasts.list;
    assert_eq!(toasts.len(), 1);
    assert_eq!(toasts[0].level, Level::Error);
    // The error in full, in the toast as well as the status bar.
    let full = "truncated.igs:62: truncated file: the last record is 59 columns long";
    assert!(toasts[0].text.contains(full), "{}", toasts[0].text);
    assert_eq!(h.query_all_by_label_contains(full).count(), 2);
    // Closed by its button.
    click(&mut h, "close notification");
    assert!(h.state().toasts.list.is_empty());
    assert_eq!(h.query_all_by_label_contains(full).count(), 1, "the status bar alone");
    assert!(h.query_by_label("close notification").is_none());

    // An import's warnings: a toast pointing to the Messages tab.
    let obj = dir.join("tri.obj");
    std::fs::write(&obj, "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("write");
    h.state_mut().apply([AppCommand::Open(obj)]);
    idle(&mut h);
    h.run_steps(2);
    let t = h.state().toasts.list.last().expect("a toast").clone();
    assert!(t.level == Level::Warning && t.to_messages && t.text.contains("material library not loaded"), "{t:?}");
    h.state_mut().settings.show_side_panel = false;
    h.run_steps(2);
    click(&mut h, "see the Messages tab");
    assert_eq!(h.state().side_tab, SideTab::Messages);
    assert!(h.state().settings.show_side_panel, "the side panel unfolds");

    // Toasts expire.
    h.state_mut().notify(Level::Info, "a passing note".into(), false);
    h.run_steps(2);
    assert!(h.query_by_label("a passing note").is_some());
    for t in &mut h.state_mut().toasts.list {
        t.expires = Instant::now();
    }
    h.run_steps(2);
    assert!(h.state().toasts.list.is_empty() && h.query_by_label("a passing note").is_none());
    assert!(Level::Error.lifetime() > Level::Info.lifetime());
    let _ = std::fs::remove_dir_all(&dir);
}
