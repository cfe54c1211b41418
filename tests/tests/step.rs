//! STEP import: the shared STEP files load with the faces, surface types, parts, colours and
//! unit they hold; and each OCC model's STEP form (written by OpenCASCADE from its IGES form)
//! traces to the same hits as the IGES form with the same rays.

use std::path::Path;

use glam::DVec3;
use import::iges::Options;
use import::step::load_step;
use renderer::math::Ray;
use renderer::trace_scene::{GeometrySettings, TraceScene};

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models").join(name)
}

/// file, faces, surfaces by type, parts, colours, unit.
type Expect = (&'static str, usize, &'static str, usize, usize, &'static str);

const SHARED: [Expect; 4] = [
    ("step/splinecage.stp", 4, "B-spline: 4", 1, 1, "mm"),
    ("step/linkrods.step.gz", 37, "B-spline: 18, cylinder: 4, plane: 6, torus: 9", 1, 0, "mm"),
    (
        "step/Ventilator.stp.gz",
        305,
        "B-spline: 189, cone: 43, cylinder: 17, extrusion: 26, plane: 10, revolution: 4, torus: 16",
        1,
        0,
        "mm",
    ),
    ("step/race_car_nose.stp.gz", 141, "B-spline: 69, cylinder: 34, extrusion: 7, plane: 17, torus: 14", 2, 0, "metre"),
];

#[test]
fn shared_step_files_load_with_their_faces_parts_colours_and_unit() {
    let mut failures = Vec::new();
    for (file, faces, kinds, parts, colours, unit) in SHARED {
        let r = load_step(&data(file), &Options::default()).unwrap_or_else(|e| panic!("{file}: {e}"));
        let rep = &r.report;
        let got = (rep.faces, rep.surface_summary(), rep.parts, rep.colours, rep.units.as_str());
        if got != (faces, kinds.to_string(), parts, colours, unit) {
            failures.push(format!("{file}: got {got:?}\n  {rep}"));
        }
        // Exact surfaces: every patch checked against the source surface.
        if rep.failed != 0 || rep.approximated_pieces != 0 || rep.max_error > 1e-8 * rep.diagonal {
            let worst = r.scene.origins.iter().max_by(|a, b| a.max_error.total_cmp(&b.max_error));
            failures.push(format!("{file}: {rep}\n  worst: {worst:?}"));
        }
        let covered: usize = r.scene.origins.iter().map(|o| o.patches.len()).sum();
        if covered != r.scene.patches.len() || r.scene.parts.len() != parts {
            failures.push(format!("{file}: {covered} of {} patches have an origin", r.scene.patches.len()));
        }
        if r.scene.origins.iter().any(|o| o.entity >= 0) {
            failures.push(format!("{file}: an origin that is not a STEP face"));
        }
        // Every trim lies in a finite, sane part of its surface's domain, and the scene builds.
        for (k, t) in r.scene.trim_surfaces.iter().enumerate() {
            let (mut lo, mut hi) = (glam::DVec2::splat(f64::INFINITY), glam::DVec2::splat(f64::NEG_INFINITY));
            for q in t.loops.iter().flat_map(|l| &l.segments).flat_map(|s| &s.p) {
                (lo, hi) = (lo.min(*q), hi.max(*q));
            }
            let extent = (hi - lo).max_element();
            if !((hi - lo).is_finite() && extent < 1e9 && extent > 1e-9 * (1.0 + lo.abs().max_element())) {
                let patch = r.scene.patch_trims.iter().find(|p| p.surface as usize == k).map_or(0, |p| p.patch);
                let face = r.scene.origins.iter().find(|o| o.patches.contains(&patch)).map_or(0, |o| o.de_line);
                failures.push(format!("{file}: the trims of face #{face} span {lo} to {hi}"));
            }
        }
        let ts = TraceScene::build(&r.scene, &GeometrySettings::default());
        if ts.trims.warnings.iter().any(|w| w.contains("floating-point")) {
            failures.push(format!("{file}: {:?}", ts.trims.warnings));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Rays through a grid over the model's box from three directions, and their hits.
fn rays(ts: &TraceScene) -> Vec<Ray> {
    let (c, d) = (ts.bounds.center(), ts.bounds.diagonal());
    let mut out = Vec::new();
    for dir in [DVec3::new(1.0, 0.7, 1.3), DVec3::new(-0.4, 1.0, -0.2), DVec3::new(0.1, -0.3, 1.0)] {
        let dir = dir.normalize();
        let (a, b) = dir.any_orthonormal_pair();
        let n = 60;
        for j in 0..n {
            for i in 0..n {
                let (x, y) = ((i as f64 + 0.37) / n as f64 - 0.5, (j as f64 + 0.61) / n as f64 - 0.5);
                let o = c + (a * x + b * y) * d - dir * d;
                out.push(Ray::new(o, dir));
            }
        }
    }
    out
}

/// Whether the hit (or miss) of `ray` in `ts` changes within `r` of it (a trim or
/// silhouette edge lies within `r`).
fn near_an_edge(ts: &TraceScene, ray: &Ray, r: f64) -> bool {
    let (a, b) = ray.dir.any_orthonormal_pair();
    let here = ts.intersect(ray).map(|h| h.t);
    [a, -a, b, -b].iter().any(|off| {
        let there = ts.intersect(&Ray::new(ray.origin + *off * r, ray.dir)).map(|h| h.t);
        match (here, there) {
            (Some(x), Some(y)) => (x - y).abs() > 10.0 * r,
            (None, None) => false,
            _ => true,
        }
    })
}

#[test]
fn occ_models_trace_the_same_as_step_and_iges() {
    let mut failures = Vec::new();
    let mut summary = Vec::new();
    for name in ["bottle", "bracket", "carbody", "holeplate", "knob"] {
        let iges = import::iges::load_iges(&data(&format!("occ/{name}.igs")), &Options::default())
            .unwrap_or_else(|e| panic!("{name}.igs: {e}"));
        let step = load_step(&data(&format!("occ/{name}.stp.gz")), &Options::default())
            .unwrap_or_else(|e| panic!("{name}.stp: {e}"));
        if step.report.faces != iges.report.nurbs_surfaces || step.report.failed != 0 {
            failures.push(format!(
                "{name}: STEP {} faces, IGES {} surfaces: {}",
                step.report.faces, iges.report.nurbs_surfaces, step.report
            ));
        }
        let ti = TraceScene::build(&iges.scene, &GeometrySettings::default());
        let tstep = TraceScene::build(&step.scene, &GeometrySettings::default());
        let diag = ti.bounds.diagonal();
        let (mut same, mut hits, mut at_edges, mut beyond) = (0, 0, 0, Vec::new());
        for ray in rays(&ti) {
            let (a, b) = (ti.intersect(&ray), tstep.intersect(&ray));
            let agree = match (&a, &b) {
                (Some(a), Some(b)) => (a.point - b.point).length() <= 1e-9 * diag,
                (None, None) => true,
                _ => false,
            };
            hits += usize::from(a.is_some());
            if agree {
                same += 1;
            } else if near_an_edge(&ti, &ray, 1e-5 * diag) || near_an_edge(&tstep, &ray, 1e-5 * diag) {
                at_edges += 1;
            } else {
                beyond.push((ray.origin, a.map(|h| h.point), b.map(|h| h.point)));
            }
        }
        summary.push(format!("{name}: {same} same ({hits} hits), {at_edges} at edges, {} beyond", beyond.len()));
        if !beyond.is_empty() || at_edges * 200 > same {
            failures.push(format!(
                "{name}: {} disagree away from edges, {at_edges} at edges: {:?}",
                beyond.len(),
                &beyond[..beyond.len().min(3)]
            ));
        }
    }
    eprintln!("{}", summary.join("\n"));
    assert!(failures.is_empty(), "{}\n{}", failures.join("\n"), summary.join("\n"));
}

#[test]
fn fuzz_findings_load_or_fail_cleanly() {
    // Inputs `cargo fuzz run step_parse` (import/fuzz) once made the reader exhaust memory
    // (an out-of-memory finding of 2026-12-17, fixed by bounding a conic's trim range and the
    // placed instances): each must now load or fail with an error, quickly and within memory.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/fuzz/step_parse");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("data/fuzz/step_parse") {
        let path = entry.expect("entry").path();
        let bytes = std::fs::read(&path).expect("read");
        let _ = import::step::parse_step(&bytes, &path, &Options::default());
        n += 1;
    }
    assert!(n > 0);
}
