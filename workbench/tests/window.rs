//! The workbench window end to end: `.ci/gui_smoke.sh` starts this build's `freeform` under
//! Xvfb and drives it with xdotool: an IGES model opened through the built-in file browser, a
//! screenshot of the viewport checked, a surface picked, File > Screenshot written. Where Xvfb,
//! xauth, ImageMagick or xdotool are not installed (`apt-get install xvfb xauth imagemagick
//! xdotool`), the test says so and passes: the panels are tested without a display in `gui.rs`.

use std::path::Path;
use std::process::Command;

fn installed(tool: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {tool}")]).output().is_ok_and(|o| o.status.success())
}

/// One Xvfb at a time: `xvfb-run -a` races for a display number when two start together.
static XVFB: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// True where the window tests can run; else says what is missing.
fn display_tools() -> bool {
    let missing: Vec<&str> = ["xvfb-run", "xauth", "import", "identify", "/usr/bin/convert", "xdotool"]
        .into_iter()
        .filter(|t| !installed(t))
        .collect();
    if !missing.is_empty() {
        eprintln!(
            "skipped the window check: {} not installed (apt-get install xvfb xauth imagemagick xdotool)",
            missing.join(", ")
        );
    }
    missing.is_empty()
}

#[test]
fn a_command_line_file_that_fails_to_load_closes_the_window_with_the_error() {
    if !display_tools() {
        return;
    }
    let _one = XVFB.lock().unwrap_or_else(|p| p.into_inner());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let dir = std::env::temp_dir().join(format!("freeform-window-bad-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("home")).expect("temp dir");
    let text = std::fs::read(root.join("data/models/iges/bladex_root.iges")).expect("the model");
    let bad = dir.join("truncated.igs");
    std::fs::write(&bad, &text[..5000]).expect("write");
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24", env!("CARGO_BIN_EXE_freeform"), "gui"])
        .arg(&bad)
        .env("HOME", dir.join("home"))
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("xvfb-run runs");
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the workbench exited 0 on a truncated file: {text}");
    assert!(text.contains("truncated.igs:62: truncated file"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_window_opens_a_model_through_the_browser_shows_it_picks_and_takes_a_screenshot() {
    if !display_tools() {
        return;
    }
    let _one = XVFB.lock().unwrap_or_else(|p| p.into_inner());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = Command::new("bash")
        .arg(root.join(".ci/gui_smoke.sh"))
        .arg("data/models/iges/bladex_root.iges")
        .env("FREEFORM_BIN", env!("CARGO_BIN_EXE_freeform"))
        .current_dir(&root)
        .output()
        .expect("bash runs the smoke script");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{text}");
    eprintln!("{text}");
}
