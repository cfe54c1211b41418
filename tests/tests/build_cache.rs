//! The build cache on disk (`import::cache::trace_scene`): a scene built once is read back and
//! traces exactly as built; a damaged file is noted and built again; a changed scene misses;
//! at most eight build files are kept, the least recently used removed first.

use std::path::Path;

use import::cache::trace_scene_kept_after;
use renderer::math::Ray;

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("freeform-build-cache-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn builds(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "ffbuild"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn a_scene_built_once_is_read_back_and_traces_as_built() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/occ");
    let scene = import::load(&root.join("knob.igs")).expect("knob").scene;
    let dir = scratch("knob");
    let mut notes = Vec::new();
    let built = trace_scene_kept_after(&scene, Some(&dir), 0.0, &mut notes).expect("fits");
    assert!(notes.is_empty(), "{notes:?}");
    let files = builds(&dir);
    assert_eq!(files.len(), 1, "{files:?}");
    let read = trace_scene_kept_after(&scene, Some(&dir), 0.0, &mut notes).expect("fits");
    assert!(notes.len() == 1 && notes[0].contains("read from the cache"), "{notes:?}");
    assert_eq!(read.stats, built.stats);
    assert_eq!(read.trims.stats.culled_subpatches, built.trims.stats.culled_subpatches);
    let (c, d) = (built.bounds.center(), built.bounds.diagonal());
    let mut hits = 0;
    for i in 0..2_000 {
        let a = i as f64 * 0.61803;
        let o = c + glam::DVec3::new(a.cos(), (a * 0.37).sin(), a.sin()) * d;
        let target = c + glam::DVec3::new((a * 3.1).sin(), (a * 1.7).cos(), (a * 2.3).sin()) * 0.2 * d;
        let ray = Ray::new(o, target - o);
        let h = built.intersect(&ray);
        assert_eq!(read.intersect(&ray), h, "ray {i}");
        assert_eq!(read.occluded(&ray), built.occluded(&ray), "ray {i}");
        hits += h.is_some() as usize;
    }
    assert!(hits > 500, "{hits} hits");
    // Damaged: noted, built again and written again.
    let bytes = std::fs::read(&files[0]).expect("read");
    let mut bad = bytes.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x40;
    std::fs::write(&files[0], &bad).expect("write");
    notes.clear();
    let again = trace_scene_kept_after(&scene, Some(&dir), 0.0, &mut notes).expect("fits");
    assert!(notes.len() == 1 && notes[0].contains("damaged") && notes[0].contains("built again"), "{notes:?}");
    assert_eq!(again.stats.subpatches, built.stats.subpatches);
    let rewritten = std::fs::read(&files[0]).expect("read");
    assert!(rewritten.len() == bytes.len() && rewritten != bad, "written again");
    notes.clear();
    trace_scene_kept_after(&scene, Some(&dir), 0.0, &mut notes).expect("fits");
    assert!(notes.len() == 1 && notes[0].contains("read from the cache"), "{notes:?}");
    // A changed scene is another build; slow builds only are kept by default.
    let mut moved = scene.clone();
    moved.geometry_mut().patches.pop();
    notes.clear();
    trace_scene_kept_after(&moved, Some(&dir), 0.0, &mut notes).expect("fits");
    assert!(notes.is_empty(), "{notes:?}");
    assert_eq!(builds(&dir).len(), 2);
    moved.geometry_mut().patches.pop();
    import::cache::trace_scene(&moved, Some(&dir), &mut notes).expect("fits");
    assert_eq!(builds(&dir).len(), 2, "a build of well under a second is not worth a file");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eight_builds_are_kept_the_least_recently_used_go() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/teapot_newell_32patches_306verts.txt"),
    )
    .expect("teapot");
    let (teapot, _) = import::bezier_text::parse_bezier_text(&text, Path::new("teapot")).expect("teapot");
    let dir = scratch("prune");
    let mut notes = Vec::new();
    let scene_of = |k: usize| {
        renderer::scene::Scene::from(renderer::scene::Geometry {
            patches: teapot[..20 + k]
                .iter()
                .map(|p| renderer::scene::ScenePatch { patch: (*p).into(), material: 0 })
                .collect(),
            ..Default::default()
        })
    };
    for k in 0..10 {
        trace_scene_kept_after(&scene_of(k), Some(&dir), 0.0, &mut notes).expect("fits");
        if k == 5 {
            // The first scene used again: it stays.
            std::thread::sleep(std::time::Duration::from_millis(20));
            trace_scene_kept_after(&scene_of(0), Some(&dir), 0.0, &mut notes).expect("fits");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert_eq!(builds(&dir).len(), 8);
    notes.clear();
    trace_scene_kept_after(&scene_of(0), Some(&dir), 0.0, &mut notes).expect("fits");
    assert!(notes.iter().any(|n| n.contains("read from the cache")), "the first, used again, was kept: {notes:?}");
    notes.clear();
    trace_scene_kept_after(&scene_of(1), Some(&dir), 0.0, &mut notes).expect("fits");
    assert!(notes.is_empty(), "the second, least recently used, was removed: {notes:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fuzzer_findings_stay_fixed() {
    // Inputs `cargo fuzz run ffbuild` (import/fuzz) once hung the tracer with (a sub-patch
    // with a NaN range): each must now be refused or traced, quickly.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/fuzz/ffbuild");
    let mut n = 0;
    for f in std::fs::read_dir(&dir).expect("fuzz regression folder") {
        freeform_tests::fuzz_cases::ffbuild(&std::fs::read(f.expect("entry").path()).expect("read"));
        n += 1;
    }
    assert!(n >= 1);
}
