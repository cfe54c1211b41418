//! Load progress (issue 18, item 8): a file opening says which stage it is in, with counts
//! where there are some, and the window keeps the stages of the last load with their times.

use std::path::Path;
use std::time::Duration;

mod common;

use common::settle;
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

#[test]
fn the_scene_on_show_pauses_while_a_file_loads_and_goes_on_when_the_load_fails_or_is_cancelled() {
    use egui_kittest::kittest::Queryable;
    use std::sync::atomic::Ordering;
    use workbench::gui::jobs::Job;
    let settings = Settings { render_scale: 0.125, samples_per_pixel: 4096, ..Settings::default() };
    let mut h = Harness::builder()
        .with_size(egui::vec2(900.0, 600.0))
        .build_ui_state(|ui, wb: &mut Workbench| wb.ui(ui), Workbench::new(settings, None));
    let stats = |w: &Workbench| w.session.as_ref().expect("a session").stats();
    settle(&mut h, "passes of the default scene", |w| stats(w).samples_per_pixel >= 2);
    // Opening a file is a load; rebuilding the scene after an edit is not.
    let teapot = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/teapot_newell_32patches_306verts.txt");
    assert!(Job::open(teapot, Default::default()).loads);
    assert!(!Job::rebuild(import::default_scene()).loads);

    for cancel in [false, true] {
        // A load that lasts until the test says: it fails when told, or ends when cancelled.
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let job = Job::spawn("opening a big file".into(), true, move |cancelled| {
            while !cancelled.load(Ordering::Acquire) {
                if rx.recv_timeout(Duration::from_millis(5)).is_ok() {
                    return Err("truncated file".into());
                }
            }
            Err("cancelled".into())
        });
        h.state_mut().job = Some(job);
        settle(&mut h, "the passes in flight", |w| stats(w).paused && stats(w).tiles_in_flight == 0);
        let held = stats(h.state());
        for _ in 0..30 {
            h.step();
            std::thread::sleep(Duration::from_millis(10));
        }
        let now = stats(h.state());
        assert!(h.state().job.is_some(), "still loading");
        assert!(!now.converged);
        assert_eq!((now.tiles_done, now.generation), (held.tiles_done, held.generation), "no pass landed");
        assert!(h.query_by_label_contains("paused while the file loads").is_some());
        if cancel {
            h.state_mut().cancel_job();
        } else {
            tx.send(()).expect("the job listens");
        }
        settle(&mut h, "the load's end", |w| w.job.is_none());
        settle(&mut h, "rendering again", |w| !stats(w).paused && stats(w).tiles_done > held.tiles_done);
        assert_eq!(stats(h.state()).generation, held.generation, "the same image goes on refining");
        assert_eq!(h.state().scene.patches.len(), 32, "the teapot stays: {}", h.state().status);
    }
}
