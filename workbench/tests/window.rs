//! The workbench window end to end: `.ci/gui_smoke.sh` starts this build's `freeform` under
//! Xvfb on an IGES model and checks a screenshot of the viewport. Where Xvfb, xauth and
//! ImageMagick are not installed (`apt-get install xvfb xauth imagemagick`), the test says so
//! and passes: the panels are tested without a display in `gui.rs`.

use std::path::Path;
use std::process::Command;

fn installed(tool: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {tool}")]).output().is_ok_and(|o| o.status.success())
}

#[test]
fn the_window_opens_a_model_and_shows_it() {
    let missing: Vec<&str> =
        ["xvfb-run", "xauth", "import", "identify", "/usr/bin/convert"].into_iter().filter(|t| !installed(t)).collect();
    if !missing.is_empty() {
        eprintln!(
            "skipped the window check: {} not installed (apt-get install xvfb xauth imagemagick)",
            missing.join(", ")
        );
        return;
    }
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
