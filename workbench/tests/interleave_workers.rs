//! Interleaved sampling with the discontinuity buffer gives the same bits whether tiles are
//! traced by the session's threads or by a worker process: the frame settings carry the block
//! size over the wire, and the filter runs on the session's film.

use std::sync::Arc;
use std::time::Duration;

use renderer::render::scene_camera;
use renderer::session::{FilmView, RenderSession, SessionConfig, SessionSettings, WorkerCommand};
use renderer::trace_scene::{GeometrySettings, TraceScene};

fn run(local: usize, workers: usize) -> FilmView {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/scenes/teapot_car_paint.toml");
    let mut s = import::load(&p).expect("the car paint scene loads").scene;
    if let Some(e) = s.shading.environment.as_mut() {
        e.samples = 4;
    }
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    let cam = scene_camera(&s);
    let exe = env!("CARGO_BIN_EXE_freeform").to_string();
    let cmd = WorkerCommand { program: exe, args: vec!["worker".into(), "--threads".into(), "1".into()] };
    let config = SessionConfig { local_threads: local, workers: vec![cmd; workers], ..SessionConfig::default() };
    // With 2 camera rays a sample at discontinuities: the tiles find those from their own
    // apron of pixel centres, the same on every side of a tile border.
    let settings = SessionSettings {
        samples_per_pass: 1,
        preview: false,
        interleave: 3,
        edge_rays: 2,
        ..SessionSettings::new(40, 30, 2)
    };
    let session = RenderSession::start(Arc::new(s), Arc::new(ts), cam, settings, config).expect("start");
    let v = session.wait_converged(Duration::from_secs(300));
    let log = session.log();
    session.stop();
    v.unwrap_or_else(|| panic!("the frame did not converge; log: {log:#?}"))
}

#[test]
fn interleaved_frames_are_the_same_from_threads_and_from_a_worker() {
    let local = run(2, 0);
    assert!(local.pixels.iter().all(|p| p.is_finite()));
    assert!(local.pixels.iter().any(|p| p.x > 0.1), "the teapot is in view");
    assert_eq!(run(0, 1).pixels, local.pixels);
}
