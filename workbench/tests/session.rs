//! Render sessions with worker processes (`freeform worker`, spawned from the built binary):
//! the image is bit-identical for any number of workers, and survives workers that die, send
//! garbage, stall or speak another protocol version. Assertions are on images, counts and the
//! session log, never on wall time.

use std::process::Command;
use std::sync::Arc;
use std::time::Duration;

use renderer::camera::Camera;
use renderer::glam::DVec3;
use renderer::material::bsdf::Bsdf;
use renderer::render::scene_camera;
use renderer::scene::Scene;
use renderer::session::{FilmView, RenderSession, SessionConfig, SessionSettings, SessionStats, WorkerCommand};
use renderer::trace_scene::{GeometrySettings, TraceScene};

const EXE: &str = env!("CARGO_BIN_EXE_freeform");

fn worker(extra: &[&str]) -> WorkerCommand {
    let mut args = vec!["worker".to_string(), "--threads".into(), "1".into()];
    args.extend(extra.iter().map(|s| s.to_string()));
    WorkerCommand { program: EXE.into(), args }
}

fn scene() -> (Arc<Scene>, Arc<TraceScene>, Camera) {
    let s = import::default_scene();
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    let cam = scene_camera(&s);
    (Arc::new(s), Arc::new(ts), cam)
}

/// Without the preview, so every tile a faulty worker holds is needed for the frame (the
/// camera-change test keeps the preview).
fn settings() -> SessionSettings {
    SessionSettings { samples_per_pass: 1, preview: false, ..SessionSettings::new(96, 72, 6) }
}

fn run(local: usize, workers: Vec<WorkerCommand>, cam: Option<Camera>) -> (FilmView, SessionStats, Vec<String>) {
    run_with(settings(), local, workers, cam)
}

fn run_with(
    settings: SessionSettings,
    local: usize,
    workers: Vec<WorkerCommand>,
    cam: Option<Camera>,
) -> (FilmView, SessionStats, Vec<String>) {
    let (s, ts, c) = scene();
    let config = SessionConfig {
        local_threads: local,
        workers,
        stall_timeout: Duration::from_secs(2),
        ..SessionConfig::default()
    };
    let session = RenderSession::start(s, ts, cam.unwrap_or(c), settings, config).expect("start");
    let v = session.wait_converged(Duration::from_secs(300));
    let log = session.log();
    let st = session.stop();
    (v.unwrap_or_else(|| panic!("the frame did not converge; log: {log:#?}")), st, log)
}

/// A frame long enough (128 passes) that a faulty worker gets its tiles however late it
/// becomes ready on a loaded machine.
fn long_frame() -> SessionSettings {
    SessionSettings { samples_per_pass: 1, preview: false, ..SessionSettings::new(96, 72, 128) }
}

fn reference() -> FilmView {
    run(2, Vec::new(), None).0
}

#[test]
fn zero_one_and_two_workers_give_the_same_bits() {
    let want = reference();
    assert!(want.pixels.iter().any(|p| p.x > 0.3), "the teapot is in view");
    // Beside a local thread, workers get tiles only if the frame outlasts their start: a long one.
    let (want_long, _, _) = run_with(long_frame(), 2, Vec::new(), None);
    for (local, n) in [(1, 1), (0, 1), (0, 2), (1, 2)] {
        let (frame, want) = if local > 0 { (long_frame(), &want_long) } else { (settings(), &want) };
        let (got, st, log) = run_with(frame, local, vec![worker(&[]); n], None);
        assert!(got.pixels == want.pixels && got.aux == want.aux, "{local} local threads and {n} workers differ");
        let remote_tiles: u64 = st.workers.iter().filter(|w| w.label.contains("worker")).map(|w| w.tiles).sum();
        assert!(remote_tiles > 0, "the workers traced nothing: {st:#?} {log:#?}");
        assert!(st.workers.iter().all(|w| w.dropped.is_none()), "{log:#?}");
    }
}

#[test]
fn path_traced_frames_are_the_same_bits_on_workers() {
    // The path mode's random numbers depend on (pixel, sample, dimension) alone: two worker
    // processes trace what the local threads do (issue 22).
    let path = SessionSettings { integrator: renderer::integrator::Integrator::Path, ..settings() };
    let (want, _, _) = run_with(path, 2, Vec::new(), None);
    let (direct, _, _) = run_with(settings(), 2, Vec::new(), None);
    assert!(want.pixels != direct.pixels, "the path mode traced the direct mode's image");
    let (got, st, log) = run_with(path, 0, vec![worker(&[]); 2], None);
    assert!(got.pixels == want.pixels && got.aux == want.aux, "the workers' path-traced frame differs: {log:#?}");
    assert!(st.workers.iter().all(|w| w.dropped.is_none()), "{log:#?}");
}

#[test]
fn a_worker_killed_mid_frame_changes_nothing() {
    let (want, _, _) = run_with(long_frame(), 2, Vec::new(), None);
    let (got, st, log) = run_with(long_frame(), 0, vec![worker(&["--die-after-tiles", "5"]), worker(&[])], None);
    assert!(got.pixels == want.pixels, "the image differs after a worker died");
    assert!(log.iter().any(|l| l.contains("dropped") && l.contains("exited")), "{log:#?}");
    assert_eq!(st.workers.iter().filter(|w| !w.alive).count(), 1);
}

#[test]
fn a_worker_sending_garbage_is_dropped_and_the_frame_completes() {
    let (want, _, _) = run_with(long_frame(), 2, Vec::new(), None);
    // No local threads, and a long frame: the faulty worker surely gets its tiles.
    let (got, _, log) = run_with(long_frame(), 0, vec![worker(&["--garbage-after-tiles", "3"]), worker(&[])], None);
    assert!(got.pixels == want.pixels);
    assert!(log.iter().any(|l| l.contains("dropped: malformed message")), "{log:#?}");
}

#[test]
fn a_stalled_worker_is_dropped_and_its_tiles_traced_elsewhere() {
    // The worker stalls on its first tile.
    let (want, _, _) = run_with(long_frame(), 2, Vec::new(), None);
    let (got, st, log) = run_with(long_frame(), 1, vec![worker(&["--stall-after-tiles", "0"])], None);
    assert!(got.pixels == want.pixels);
    assert!(log.iter().any(|l| l.contains("dropped: stalled")), "{log:#?}");
    assert!(st.retraced_tiles > 0);
}

#[test]
fn a_worker_of_another_protocol_version_is_refused() {
    let (_, st, log) = run(1, vec![worker(&["--protocol-version", "999"])], None);
    let line = log.iter().find(|l| l.contains("refused")).unwrap_or_else(|| panic!("{log:#?}"));
    let ours = format!("version {}", renderer::session::protocol::PROTOCOL_VERSION);
    assert!(line.contains("version 999") && line.contains(&ours), "{line}");
    assert_eq!(st.workers_alive(), 1);
    // Through the command line, with no other worker: the render fails, and says why.
    let d = std::env::temp_dir().join(format!("freeform-session-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch");
    let out = d.join("v.png");
    let o = Command::new(EXE)
        .args(["render", "--width", "32", "--height", "24", "--spp", "1", "--threads", "0", "--out"])
        .arg(&out)
        .arg("--worker-cmd")
        .arg(format!("{EXE} worker --protocol-version 98"))
        .output()
        .expect("run freeform");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && !out.exists(), "{err}");
    assert!(err.contains("every worker was dropped"), "{err}");
    assert!(err.contains("refused") && err.contains("protocol version 98"), "{err}");
    let said = format!("the session speaks worker protocol {ours}, this worker speaks version 98");
    assert!(err.contains(&said), "{err}");
}

#[test]
fn a_camera_change_during_a_long_frame_is_honoured_within_the_tiles_in_flight() {
    let (s, ts, cam) = scene();
    let long = SessionSettings { samples_per_pass: 1, ..SessionSettings::new(96, 72, 64) };
    let config = SessionConfig { local_threads: 1, workers: vec![worker(&[])], ..SessionConfig::default() };
    let session = RenderSession::start(s, ts, cam, long, config).expect("start");
    while session.stats().workers.iter().map(|w| w.tiles).min().unwrap_or(0) < 5 {
        std::thread::sleep(Duration::from_millis(5));
    }
    let cam2 = Camera { eye: cam.eye + DVec3::new(0.5, 0.3, 0.0), ..cam };
    session.set_camera(cam2).expect("send");
    session.set_settings(settings()).expect("send");
    let got = session.wait_converged(Duration::from_secs(300)).expect("the new view converges");
    let st = session.stop();
    let capacity: usize = st.workers.iter().map(|w| w.capacity).sum();
    assert!(st.stale_tiles as usize <= capacity, "{} stale tiles, {capacity} in flight at most", st.stale_tiles);
    assert!(got.pixels == run(1, Vec::new(), Some(cam2)).0.pixels, "the new view differs from a fresh render of it");
}

#[test]
fn bench_quick_session_reports_scaling_upload_and_convergence() {
    let d = std::env::temp_dir().join(format!("freeform-session-bench-{}", std::process::id()));
    let o = Command::new(EXE)
        .args(["bench", "--quick", "--only", "session", "--out"])
        .arg(&d)
        .output()
        .expect("run freeform");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(d.join("results.csv")).expect("results.csv");
    let header: Vec<&str> = csv.lines().next().unwrap_or_default().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap_or_else(|| panic!("no column {name}"));
    let (method, rms) = (col("method"), col("rms_error"));
    for want in ["in-process", "1 worker process", "2 worker processes", "scene upload"] {
        let row = csv.lines().find(|l| l.starts_with("session,") && l.split(',').nth(method) == Some(want));
        let row = row.unwrap_or_else(|| panic!("no row `{want}`: {csv}"));
        if want.contains("worker") {
            assert_eq!(row.split(',').nth(rms), Some("0"), "workers must give the in-process image: {row}");
        }
    }
    assert!(csv.lines().any(|l| l.contains(",converge,") && l.contains("converged")), "{csv}");
}

#[test]
fn a_trimmed_scene_gives_the_same_bits_on_workers() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/scenes/hole_plate.toml");
    let s = import::load(&path).expect("hole plate").scene;
    assert!(!s.patch_trims.is_empty(), "the plate is trimmed");
    let ts = Arc::new(TraceScene::build(&s, &GeometrySettings::default()));
    let cam = scene_camera(&s);
    let s = Arc::new(s);
    let render = |local: usize, workers: Vec<WorkerCommand>| {
        let config = SessionConfig { local_threads: local, workers, ..SessionConfig::default() };
        let session = RenderSession::start(s.clone(), ts.clone(), cam, settings(), config).expect("start");
        let v = session.wait_converged(Duration::from_secs(300)).expect("converges");
        session.stop();
        v
    };
    let want = render(2, Vec::new());
    let got = render(0, vec![worker(&[]), worker(&[])]);
    assert!(got.pixels == want.pixels && got.aux == want.aux, "trimmed plate differs on workers");
}

#[test]
fn shading_edits_reach_a_worker_without_the_geometry_and_render_the_same_bits() {
    // The bench's large scene (teapots, cups and spoons), 20,000 patches: its geometry alone
    // is about 8 MB on the wire.
    let mut s = workbench::bench::scenes::large(20_000).expect("the large scene");
    // And a BTF on the first material: sent with the scene, kept by the worker after.
    use renderer::material::btf::{CompressSettings, MaterialKind, generate, surface::BtfMapping};
    let btf =
        generate(MaterialKind::Flat, 2, &CompressSettings { clusters: 1, components: 2, iterations: 1, reassign: 1 });
    let btf_bytes = renderer::material::btf::file::encode(&btf).len();
    s.shading.btfs = vec![Arc::new(btf)];
    let mapping = BtfMapping { scale: 2.0, rotation: 0.0, scheme: renderer::material::btf::Scheme::Quadrilinear };
    s.shading.materials[0].bsdf = Bsdf::Btf { btf: 0, mapping };
    let ts = Arc::new(TraceScene::build(&s, &GeometrySettings::default()));
    let cam = workbench::bench::scenes::large_camera(&s);
    let geometry_bytes = renderer::codec::encode_scene(&s).len();
    let few = SessionSettings { samples_per_pass: 1, preview: false, ..SessionSettings::new(64, 48, 2) };
    let config = SessionConfig { local_threads: 0, workers: vec![worker(&[])], ..SessionConfig::default() };
    let session = RenderSession::start(Arc::new(s.clone()), ts.clone(), cam, few, config).expect("start");
    session.wait_converged(Duration::from_secs(300)).expect("the first frame converges");
    let before = session.stats().workers[0].bytes_sent;
    // Ten edits: material colours and shininess, a light, a cutting plane.
    let mut edited = s;
    for k in 0..10 {
        let n = edited.shading.materials.len();
        let m = &mut edited.shading.materials[k % n];
        let diffuse = DVec3::new(0.1 * k as f64, 0.5, 1.0 - 0.1 * k as f64);
        m.bsdf = Bsdf::Phong { diffuse, specular: DVec3::splat(0.2), shininess: 10.0 + k as f64 };
        if k == 4 {
            edited.shading.lights =
                vec![renderer::scene::Light::Directional { towards: DVec3::new(1.0, 2.0, 0.5), intensity: DVec3::ONE }];
        }
        if k == 7 {
            let c = edited.bounds().center();
            edited.shading.clip_planes = vec![renderer::scene::ClipPlane { point: c, normal: DVec3::X }];
        }
        session.set_scene(Arc::new(edited.clone()), ts.clone()).expect("send");
    }
    let got = session.wait_converged(Duration::from_secs(300)).expect("the last edit converges");
    let log = session.log();
    let st = session.stop();
    // Built once; every edit applied to what was built.
    assert_eq!(log.iter().filter(|l| l.contains("scene built")).count(), 1, "{log:#?}");
    assert!(log.iter().any(|l| l.contains("new shading applied")), "{log:#?}");
    let sent = st.workers[0].bytes_sent - before;
    assert!(
        sent < 1 << 20 && (sent as usize) < geometry_bytes / 8 && (sent as usize) < btf_bytes,
        "{sent} bytes for 10 shading edits (the geometry is {geometry_bytes} bytes, the BTF {btf_bytes})"
    );
    assert!(st.workers[0].tiles > 0, "the worker rendered");
    // What it rendered is the edited scene: the same bits as in-process.
    let local = SessionConfig { local_threads: 2, ..SessionConfig::default() };
    let want = RenderSession::start(Arc::new(edited), ts, cam, few, local).expect("start");
    let want = want.wait_converged(Duration::from_secs(300)).expect("converges");
    assert!(got.pixels == want.pixels, "the worker's image of the edited scene differs from the in-process one");
}
