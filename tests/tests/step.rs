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

/// One face on a sphere of radius 2 (ISO 10303-42: `S(u, v) = R (cos v (cos u x + sin u y) +
/// sin v z)`) bounded by the latitudes `v0`, `v1`, the longitude `u0` and the slanted line
/// from `(u1, v0)` to `(u2, v1)` in `(u, v)`: its edges are circles and (the slanted one) a
/// chord, each with a `PCURVE` line in the sphere's `(u, v)`, which is the trim; `deg`: angles
/// in degrees (the pcurves and the plane-angle unit then in degrees).
fn sphere_patch_step([u0, u1, u2, v0, v1]: [f64; 5], deg: bool) -> String {
    let r = 2.0;
    let k = if deg { 180.0 / std::f64::consts::PI } else { 1.0 };
    let mut out = String::from("ISO-10303-21;\nHEADER;\nFILE_SCHEMA(('AUTOMOTIVE_DESIGN'));\nENDSEC;\nDATA;\n");
    let mut n = 100;
    let mut e = |out: &mut String, text: String| {
        n += 1;
        out.push_str(&format!("#{n}={text};\n"));
        n
    };
    let o = e(&mut out, "CARTESIAN_POINT('',(0.,0.,0.))".into());
    let z = e(&mut out, "DIRECTION('',(0.,0.,1.))".into());
    let x = e(&mut out, "DIRECTION('',(1.,0.,0.))".into());
    let frame = e(&mut out, format!("AXIS2_PLACEMENT_3D('',#{o},#{z},#{x})"));
    let sphere = e(&mut out, format!("SPHERICAL_SURFACE('',#{frame},{r:?})"));
    let ctx2 = e(
        &mut out,
        "(GEOMETRIC_REPRESENTATION_CONTEXT(2) PARAMETRIC_REPRESENTATION_CONTEXT() REPRESENTATION_CONTEXT('2D',''))"
            .into(),
    );
    let at = |u: f64, v: f64| DVec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin()) * r;
    let mut vertex = |out: &mut String, p: DVec3| {
        let c = e(out, format!("CARTESIAN_POINT('',({:?},{:?},{:?}))", p.x, p.y, p.z));
        e(out, format!("VERTEX_POINT('',#{c})"))
    };
    let corners = [
        vertex(&mut out, at(u0, v0)),
        vertex(&mut out, at(u1, v0)),
        vertex(&mut out, at(u2, v1)),
        vertex(&mut out, at(u0, v1)),
    ];
    // An edge along a circle (frame origin, axis, reference direction, radius) with the pcurve
    // `p + t d` in (u, v) at the circle's own parameter t (in the file's angle unit).
    let mut edge = |out: &mut String,
                    a: usize,
                    b: usize,
                    c: DVec3,
                    axis: DVec3,
                    refd: DVec3,
                    rad: f64,
                    p: [f64; 2],
                    d: [f64; 2]| {
        let cp = e(out, format!("CARTESIAN_POINT('',({:?},{:?},{:?}))", c.x, c.y, c.z));
        let ca = e(out, format!("DIRECTION('',({:?},{:?},{:?}))", axis.x, axis.y, axis.z));
        let cr = e(out, format!("DIRECTION('',({:?},{:?},{:?}))", refd.x, refd.y, refd.z));
        let cf = e(out, format!("AXIS2_PLACEMENT_3D('',#{cp},#{ca},#{cr})"));
        let circle = e(out, format!("CIRCLE('',#{cf},{rad:?})"));
        let lp = e(out, format!("CARTESIAN_POINT('',({:?},{:?}))", p[0] * k, p[1] * k));
        let ld = e(out, format!("DIRECTION('',({:?},{:?}))", d[0], d[1]));
        let lv = e(out, format!("VECTOR('',#{ld},1.)"));
        let line = e(out, format!("LINE('',#{lp},#{lv})"));
        let dr = e(out, format!("DEFINITIONAL_REPRESENTATION('',(#{line}),#{ctx2})"));
        let pc = e(out, format!("PCURVE('',#{sphere},#{dr})"));
        let sc = e(out, format!("SURFACE_CURVE('',#{circle},(#{pc}),.PCURVE_S1.)"));
        e(out, format!("EDGE_CURVE('',#{},#{},#{sc},.T.)", corners[a], corners[b]))
    };
    let mut lat = |out: &mut String, a, b, v: f64| {
        edge(out, a, b, DVec3::Z * (r * v.sin()), DVec3::Z, DVec3::X, r * v.cos(), [0.0, v], [1.0, 0.0])
    };
    let e1 = lat(&mut out, 0, 1, v0);
    let e3 = lat(&mut out, 3, 2, v1);
    // A meridian at u: the circle of radius r in the plane of (cos u, sin u, 0) and z, its
    // parameter the latitude.
    let mut lon = |out: &mut String, a, b, u: f64| {
        let xr = DVec3::new(u.cos(), u.sin(), 0.0);
        edge(out, a, b, DVec3::ZERO, xr.cross(DVec3::Z), xr, r, [u, 0.0], [0.0, 1.0])
    };
    let e4 = lon(&mut out, 0, 3, u0);
    // The slanted side: the chord between its corners (parameter 0 to 1), with the pcurve
    // from (u1, v0) to (u2, v1) at the same parameter.
    let (a, b) = (at(u1, v0), at(u2, v1));
    let mut vector = |out: &mut String, p: DVec3, d: DVec3| {
        let n = d.normalize();
        let pt = e(out, format!("CARTESIAN_POINT('',({:?},{:?},{:?}))", p.x, p.y, p.z));
        let dd = e(out, format!("DIRECTION('',({:?},{:?},{:?}))", n.x, n.y, n.z));
        let v = e(out, format!("VECTOR('',#{dd},{:?})", d.length()));
        (pt, v)
    };
    let (ap, av) = vector(&mut out, a, b - a);
    let (pp, pv) = vector(&mut out, DVec3::new(u1, v0, 0.0) * k, DVec3::new(u2 - u1, v1 - v0, 0.0) * k);
    let chord = e(&mut out, format!("LINE('',#{ap},#{av})"));
    let pline = e(&mut out, format!("LINE('',#{pp},#{pv})"));
    let dr = e(&mut out, format!("DEFINITIONAL_REPRESENTATION('',(#{pline}),#{ctx2})"));
    let pc = e(&mut out, format!("PCURVE('',#{sphere},#{dr})"));
    let sc = e(&mut out, format!("SURFACE_CURVE('',#{chord},(#{pc}),.PCURVE_S1.)"));
    let e2 = e(&mut out, format!("EDGE_CURVE('',#{},#{},#{sc},.T.)", corners[1], corners[2]));
    let oe: Vec<usize> = [(e1, "T"), (e2, "T"), (e3, "F"), (e4, "F")]
        .iter()
        .map(|(c, s)| e(&mut out, format!("ORIENTED_EDGE('',*,*,#{c},.{s}.)")))
        .collect();
    let lp = e(&mut out, format!("EDGE_LOOP('',(#{},#{},#{},#{}))", oe[0], oe[1], oe[2], oe[3]));
    let bound = e(&mut out, format!("FACE_OUTER_BOUND('',#{lp},.T.)"));
    let face = e(&mut out, format!("ADVANCED_FACE('',(#{bound}),#{sphere},.T.)"));
    let shell = e(&mut out, format!("OPEN_SHELL('',(#{face}))"));
    e(&mut out, format!("SHELL_BASED_SURFACE_MODEL('',(#{shell}))"));
    if deg {
        out.push_str(
            "#1=( NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.) );\n\
             #2=PLANE_ANGLE_MEASURE_WITH_UNIT(PLANE_ANGLE_MEASURE(0.0174532925199433),#1);\n\
             #3=DIMENSIONAL_EXPONENTS(0.,0.,0.,0.,0.,0.,0.);\n\
             #4=( CONVERSION_BASED_UNIT('DEGREE',#2) NAMED_UNIT(#3) PLANE_ANGLE_UNIT() );\n\
             #5=( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );\n\
             #6=( GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#5,#4)) REPRESENTATION_CONTEXT('','') );\n",
        );
    }
    out.push_str("ENDSEC;\nEND-ISO-10303-21;\n");
    out
}

/// A face on a sphere trimmed by two latitudes, a longitude and a slanted line in `(u, v)`
/// (pcurves in the file's angles): rays aimed 1e-9 radians inside each side hit it, rays 1e-9
/// outside miss it, so its trims are the file's lines exactly (before, the trims of spheres,
/// tori and extruded circles were cubics fitted in the arc's parameter within the tolerance:
/// a line of constant angle stays one, the slanted line did not). The same in a file whose
/// angles are in degrees (the pcurves rescaled to radians).
#[test]
fn a_sphere_trimmed_along_latitudes_a_longitude_and_a_slanted_line_is_exact() {
    let sides = [0.3, 1.4, 1.0, 0.2, 0.9];
    let [u0, u1, u2, v0, v1] = sides;
    for deg in [false, true] {
        let text = sphere_patch_step(sides, deg);
        let r = import::step::parse_step(text.as_bytes(), Path::new("sphere.stp"), &Options::default())
            .unwrap_or_else(|e| panic!("{e}\n{text}"));
        let rep = &r.report;
        assert!(rep.faces == 1 && rep.failed == 0 && rep.approximated_pieces == 0, "{rep}\n{:?}", r.warnings);
        assert_eq!(rep.max_trim_error, 0.0, "{rep}");
        assert!(r.scene.patch_trims.iter().all(|t| t.angular == [true, true]), "{:?}", r.scene.patch_trims);
        let ts = TraceScene::build(&r.scene, &GeometrySettings::default());
        let (mut checked, mut wrong) = (0, Vec::new());
        let d = 1e-9;
        for k in 0..=8 {
            let f = 0.05 + 0.9 * k as f64 / 8.0;
            // A point on each side and the direction into the face there, in (u, v).
            let slant = glam::DVec2::new(v1 - v0, u1 - u2).normalize();
            for (on, into) in [
                (glam::DVec2::new(u0, v0 + (v1 - v0) * f), glam::DVec2::X),
                (glam::DVec2::new(u1 + (u2 - u1) * f, v0 + (v1 - v0) * f), -slant),
                (glam::DVec2::new(u0 + (u1 - u0) * f, v0), glam::DVec2::Y),
                (glam::DVec2::new(u0 + (u2 - u0) * f, v1), -glam::DVec2::Y),
            ] {
                for (q, inside) in [(on + into * d, true), (on - into * d, false), (on + into * 0.02, true)] {
                    let dir = DVec3::new(q.y.cos() * q.x.cos(), q.y.cos() * q.x.sin(), q.y.sin());
                    let hit = ts.intersect(&Ray::new(dir * 6.0, -dir));
                    let kept = hit.is_some_and(|h| (h.point - dir * 2.0).length() < 1e-9);
                    checked += 1;
                    if kept != inside {
                        wrong.push((q, inside, hit.map(|h| h.point)));
                    }
                }
            }
        }
        assert!(wrong.is_empty(), "degrees {deg}: {} of {checked} wrong: {wrong:?}", wrong.len());
    }
}
