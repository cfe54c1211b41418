//! Load progress (issue 18, item 8): a file opening says which stage it is in, with counts
//! where there are some, and the window keeps the stages of the last load with their times.

use std::path::Path;
use std::time::Duration;

use egui_kittest::Harness;
use workbench::gui::{Settings, Workbench};

#[test]
fn opening_a_scene_reports_each_object_and_stage() {
    let bottle = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/occ/bottle.igs");
    let dir = std::env::temp_dir().join(format!("freeform-progress-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = bottle.display().to_string().replace('\\', "/");
    let text = format!("[[object]]\nfile = \"{file}\"\n\n[[object]]\nfile = \"{file}\"\ntranslate = [200, 0, 0]\n");
    std::fs::write(dir.join("two.toml"), text).expect("scene file");

    let settings = Settings { render_scale: 0.125, samples_per_pixel: 1, ..Settings::default() };
    let mut h = Harness::builder()
        .with_size(egui::vec2(900.0, 600.0))
        .build_ui_state(|ui, wb: &mut Workbench| wb.ui(ui), Workbench::new(settings, Some(dir.join("two.toml"))));
    let job = h.state().job.as_ref().expect("the open runs as a job");
    let progress = job.progress.clone();
    for _ in 0..4000 {
        h.step();
        if h.state().job.is_none() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(h.state().scene.patches.len(), 2 * 83, "{}", h.state().status);
    let stages: Vec<String> = h.state().load_stages.iter().map(|(_, s)| s.clone()).collect();
    assert_eq!(stages, progress.seen().into_iter().map(|(_, s)| s).collect::<Vec<_>>());
    let has = |want: &str| stages.iter().any(|s| s.starts_with(want));
    assert!(has("object 1 of 2: reading bottle.igs"), "{stages:#?}");
    assert!(has("object 2 of 2: placing bottle.igs again"), "{stages:#?}");
    assert!(has("building 166 patches"), "{stages:#?}");
    // Converted here, or read from the model cache a run before.
    let converted = stages.iter().any(|s| s.contains("converting surfaces (0 / 72)"));
    let cached = h.state().doc.warnings.iter().any(|w| w.contains("model cache"));
    assert!(converted || cached, "{stages:#?}");
    let times: Vec<f64> = h.state().load_stages.iter().map(|(t, _)| *t).collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "{times:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
