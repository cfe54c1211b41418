//! IGES entities checked on hand-written files against their closed forms: 122 tabulated
//! cylinders and 118 ruled surfaces (both flags, both forms), 143/141 bounded surfaces with
//! 106 polylines and 104 ellipses as boundaries, 408 instances of 308 subfigures.

use freeform_tests::{IgesEntity as E, iges_file};
use glam::DVec3;
use import::iges::{Options, Report, parse_iges};
use renderer::math::Ray;
use renderer::scene::Scene;
use renderer::trace_scene::{GeometrySettings, TraceScene};

fn load(entities: &[E]) -> (Scene, Report, Vec<String>) {
    let text = iges_file(entities);
    let r = parse_iges(text.as_bytes(), std::path::Path::new("hand.igs"), &Options::default()).expect("parses");
    (r.scene, r.report, r.warnings)
}

/// The height of the first surface a ray straight down through `(x, y)` hits.
fn height(ts: &TraceScene, x: f64, y: f64) -> Option<f64> {
    ts.intersect(&Ray::new(DVec3::new(x, y, 10.0), DVec3::NEG_Z)).map(|h| h.point.z)
}

#[test]
fn tabulated_cylinder_is_its_directrix_swept_exactly() {
    // Directrix: the quadratic B-spline (0,0,0) (1,2,0) (2,0,0); generatrix to L = (0,0,3).
    let (s, r, w) =
        load(&[E::sub(126, 0, "2,2,1,0,1,0,0,0,0,1,1,1,1,1,1,0,0,0,1,2,0,2,0,0,0,1,0,0,1"), E::new(122, 0, "1,0,0,3")]);
    assert_eq!((r.nurbs_surfaces, r.failed), (1, 0), "{w:?}");
    assert!(r.max_error < 1e-12, "{r}");
    let o = &s.origins[0];
    assert_eq!((o.entity, o.degree, o.approximated), (122, (2, 1), false));
    // S(u, v) = C(u) + v (L - C(0)); C(1/2) = (1, 1, 0).
    let p = s.patches[0].patch.eval(0.5, 0.5);
    assert!((p - DVec3::new(1.0, 1.0, 1.5)).length() < 1e-12, "{p}");
}

#[test]
fn ruled_surfaces_join_their_curves_by_parameter_or_arc_length() {
    let lines = |form: i32, dirflg: &'static str| {
        let ruled = match dirflg {
            "0" => "1,3,0,0",
            _ => "1,3,1,0",
        };
        load(&[E::sub(110, 0, "0,0,0,1,0,0"), E::sub(110, 0, "0,1,1,1,1,1"), E::new(118, form, ruled)])
    };
    for form in [0, 1] {
        let (s, r, w) = lines(form, "0");
        assert_eq!((r.nurbs_surfaces, r.failed), (1, 0), "{w:?}");
        assert!(r.max_error < 1e-9, "{r}");
        let q = s.patches.iter().find_map(|p| {
            let a = p.patch.eval(0.0, 0.0);
            (a.length() < 1e-12).then(|| p.patch.eval(1.0, 1.0))
        });
        assert!(q.is_some());
        // Same direction: S(u, v) = (u, v, v) everywhere.
        for p in &s.patches {
            for (u, v) in [(0.3, 0.6), (0.9, 0.1)] {
                let x = p.patch.eval(u, v);
                assert!((x.z - x.y).abs() < 1e-9, "form {form}: {x}");
            }
        }
        // DIRFLG = 1: the second line runs backwards, so S(u, 1/2) = (1/2, 1/2, 1/2) for all u.
        let (s, r, _) = lines(form, "1");
        assert!(r.max_error < 1e-9, "{r}");
        for p in &s.patches {
            let x = p.patch.eval(0.37, 0.5);
            assert!((x - DVec3::splat(0.5)).length() < 1e-9, "form {form} reversed: {x}");
        }
    }
}

#[test]
fn ruled_surfaces_by_parameter_are_exact_between_rational_curves() {
    // Two rational quarter circles of radius 1 at z = 0 and z = 1 (126, weights 1, 1/sqrt 2,
    // 1): form 1 joins them into an exact quarter cylinder; a circle and a line into a cone-like
    // rational surface that must equal (1 - v) C1 + v C2 exactly.
    let arc = |z: &str| format!("2,2,0,0,0,0,0,0,0,1,1,1,1,0.7071067811865476,1,1,0,{z},1,1,{z},0,1,{z},0,1,0,0,1");
    let (arc0, arc1) = (arc("0"), arc("1"));
    let (s, r, w) = load(&[E::sub(126, 0, &arc0), E::sub(126, 0, &arc1), E::new(118, 1, "1,3,0,0")]);
    assert_eq!((r.nurbs_surfaces, r.failed, r.approximated_pieces), (1, 0, 0), "{w:?} {r}");
    assert!(s.patches.iter().all(|p| p.patch.is_rational() && p.patch.degree() == [4, 1]));
    for p in &s.patches {
        for k in 0..=10 {
            for j in 0..=4 {
                let x = p.patch.eval(k as f64 / 10.0, j as f64 / 4.0);
                assert!((x.truncate().length() - 1.0).abs() < 1e-14, "radius {} at {x}", x.truncate().length());
            }
        }
    }
    let (s, r, w) = load(&[E::sub(126, 0, &arc0), E::sub(110, 0, "0,0,1,1,1,1"), E::new(118, 1, "1,3,0,0")]);
    assert_eq!((r.failed, r.approximated_pieces), (0, 0), "{w:?}");
    assert!(r.max_error < 1e-14, "{r}");
    assert!(!s.origins[0].approximated);
}

/// The unit square z = 0 as a bilinear 128.
const SQUARE: &str = "1,1,1,1,0,0,1,0,0,0,0,1,1,0,0,1,1,1,1,1,1,0,0,0,1,0,0,0,1,0,1,1,0,0,1,0,1";

#[test]
fn bounded_surfaces_trim_by_their_boundaries() {
    // 143 on the square bounded by one 141 whose parameter-space curve is a 106 polygon
    // around [0.25, 0.75]^2, and a second 143 with an ellipse (104 moved by a 124) hole.
    let (s, r, w) = load(&[
        E::sub(128, 0, SQUARE),
        E::sub(106, 11, "1,5,0,0.25,0.25,0.75,0.25,0.75,0.75,0.25,0.75,0.25,0.25"),
        E::sub(141, 0, "1,1,1,1,0,1,1,3"),
        E::new(143, 0, "1,1,1,5"),
    ]);
    assert_eq!((r.nurbs_surfaces, r.trimmed_surfaces, r.loops, r.failed), (1, 1, 1, 0), "{w:?} {r}");
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    assert_eq!(height(&ts, 0.5, 0.5), Some(0.0));
    assert_eq!(height(&ts, 0.7, 0.3), Some(0.0));
    assert_eq!(height(&ts, 0.1, 0.5), None);
    assert_eq!(height(&ts, 0.8, 0.8), None);

    // Ellipse x^2/0.3^2 + y^2/0.2^2 = 1 (A = 1/0.09, C = 1/0.04, F = -1), full (start = end),
    // moved to (0.5, 0.5); SENSE = 2 reverses it, which even-odd classification ignores.
    let mut ellipse = E::sub(104, 1, "11.111111111111111,0,25,0,0,-1,0,0.3,0,0.3,0");
    ellipse.transform = 5;
    let (s, r, w) = load(&[
        E::sub(128, 0, SQUARE),
        ellipse,
        E::sub(124, 0, "1,0,0,0.5,0,1,0,0.5,0,0,1,0"),
        E::sub(141, 0, "1,1,1,1,0,2,1,3"),
        E::new(143, 0, "1,1,1,7"),
    ]);
    assert_eq!((r.trimmed_surfaces, r.failed), (1, 0), "{w:?} {r}");
    assert!(r.max_trim_error < 1e-4, "{r}");
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    assert_eq!(height(&ts, 0.5, 0.5), Some(0.0));
    assert_eq!(height(&ts, 0.5 + 0.29, 0.5), Some(0.0));
    assert_eq!(height(&ts, 0.5, 0.5 + 0.19), Some(0.0));
    assert_eq!(height(&ts, 0.5 + 0.31, 0.5), None);
    assert_eq!(height(&ts, 0.5 + 0.25, 0.5 + 0.15), None); // outside: 0.69 + 0.56 > 1
}

#[test]
fn subfigure_instances_place_their_definition() {
    // A 308 holding the square, placed twice by 408s: at (10, 0, 0) scaled 2, and as is.
    let (s, r, w) = load(&[
        E::sub(128, 0, SQUARE),
        E::sub(308, 0, "0,3Hsq,1,1"),
        E::new(408, 0, "3,10,0,0,2"),
        E::new(408, 0, "3,0,0,0,1"),
    ]);
    assert_eq!((r.nurbs_surfaces, r.failed, r.skipped.len()), (2, 0, 0), "{w:?} {r}");
    let b = s.bounds();
    assert!((b.min - DVec3::ZERO).length() < 1e-12 && (b.max - DVec3::new(12.0, 2.0, 0.0)).length() < 1e-12, "{b:?}");
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    assert_eq!(height(&ts, 11.5, 1.5), Some(0.0));
    assert_eq!(height(&ts, 5.0, 0.5), None);
}

#[test]
fn bad_analytic_entities_are_named_and_skipped() {
    // A 122 whose directrix is a point entity, a 118 naming a missing D entry, a 104 that is
    // not in standard position: each skipped with its DE in the warning, the square kept.
    let (s, r, w) = load(&[
        E::new(128, 0, SQUARE),
        E::sub(116, 0, "0,0,0"),
        E::new(122, 0, "3,0,0,1"),
        E::new(118, 1, "99,3,0,0"),
        E::sub(104, 1, "1,2,1,0,0,-1,0,1,0,1,0"),
        E::sub(141, 0, "1,1,1,1,0,1,1,9"),
        E::new(143, 0, "1,1,1,11"),
    ]);
    assert_eq!(s.patches.len(), r.patches);
    assert_eq!(r.failed, 2, "{w:?}");
    assert!(w.iter().any(|m| m.contains("122 at D 5") && m.contains("116")), "{w:?}");
    assert!(w.iter().any(|m| m.contains("118 at D 7") && m.contains("out of range")), "{w:?}");
    assert!(w.iter().any(|m| m.contains("standard position")), "{w:?}");
}

#[test]
fn model_space_only_trim_curves_are_projected_onto_the_surface() {
    // A 144 on the square (moved by a 124 to x + 10) whose 142 has no parameter-space curve:
    // its model-space circle (100, centre (10.5, 0.5), radius 0.25) is projected.
    let mut square = E::sub(128, 0, SQUARE);
    square.transform = 3;
    let (s, r, w) = load(&[
        square,
        E::sub(124, 0, "1,0,0,10,0,1,0,0,0,0,1,0"),
        E::sub(100, 0, "0,10.5,0.5,10.75,0.5,10.75,0.5"),
        E::sub(142, 0, "0,1,0,5,2"),
        E::new(144, 0, "1,1,0,7"),
    ]);
    assert_eq!((r.trimmed_surfaces, r.loops, r.failed), (1, 1, 0), "{w:?} {r}");
    assert!(w.iter().any(|m| m.contains("1 trim curves projected")), "{w:?}");
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    assert_eq!(height(&ts, 10.5, 0.5), Some(0.0));
    assert_eq!(height(&ts, 10.5 + 0.24, 0.5), Some(0.0));
    assert_eq!(height(&ts, 10.5, 0.5 - 0.24), Some(0.0));
    assert_eq!(height(&ts, 10.5 + 0.26, 0.5), None);
    assert_eq!(height(&ts, 10.1, 0.1), None);
    // The loop is the circle in (s, t): radius 0.25 about (0.5, 0.5) to the tolerance.
    let l = &s.trim_surfaces[0].loops[0];
    for seg in &l.segments {
        for k in 0..=8 {
            let q = seg.eval(k as f64 / 8.0);
            assert!(((q - glam::DVec2::splat(0.5)).length() - 0.25).abs() < 1e-4, "{q}");
        }
    }
}

#[test]
fn brep_faces_are_trimmed_by_their_loops() {
    // A 186 solid -> 514 shell -> 510 face on the square, one 508 loop of four 504 edges
    // (110 lines in model space, the third stored backwards and used with OF = 0), projected
    // onto the surface; then the same loop with parameter-space curves given in the 508.
    let brep = |pcurves: bool| {
        let edge = |n: usize, of: i32, pc: usize| {
            if pcurves { format!("0,13,{n},{of},1,0,{pc}") } else { format!("0,13,{n},{of},0") }
        };
        let lp = format!("4,{},{},{},{}", edge(1, 1, 23), edge(2, 1, 25), edge(3, 0, 27), edge(4, 1, 29));
        let text = [
            "0.2,0.2,0,0.8,0.2,0",
            "0.8,0.2,0,0.8,0.8,0",
            "0.2,0.8,0,0.8,0.8,0", // backwards: d -> c
            "0.2,0.8,0,0.2,0.2,0",
        ];
        let uv = ["0.2,0.2,0,0.8,0.2,0", "0.8,0.2,0,0.8,0.8,0", "0.8,0.8,0,0.2,0.8,0", "0.2,0.8,0,0.2,0.2,0"];
        let (s, r, w) = load(&[
            E::sub(128, 0, SQUARE),
            E::sub(502, 1, "4,0.2,0.2,0,0.8,0.2,0,0.8,0.8,0,0.2,0.8,0"),
            E::sub(110, 0, text[0]),
            E::sub(110, 0, text[1]),
            E::sub(110, 0, text[2]),
            E::sub(110, 0, text[3]),
            E::sub(504, 1, "4,5,3,1,3,2,7,3,2,3,3,9,3,4,3,3,11,3,4,3,1"),
            E::sub(508, 1, &lp),
            E::sub(510, 1, "1,1,1,15"),
            E::sub(514, 1, "1,17,1"),
            E::new(186, 0, "19,1,0"),
            E::sub(110, 0, uv[0]),
            E::sub(110, 0, uv[1]),
            E::sub(110, 0, uv[2]),
            E::sub(110, 0, uv[3]),
        ]);
        assert_eq!((r.nurbs_surfaces, r.trimmed_surfaces, r.loops, r.failed), (1, 1, 1, 0), "{w:?} {r}");
        assert!(!w.iter().any(|m| m.contains("gap")), "{w:?}");
        assert_eq!(w.iter().any(|m| m.contains("4 trim curves projected")), !pcurves, "{w:?}");
        let ts = TraceScene::build(&s, &GeometrySettings::default());
        assert_eq!(height(&ts, 0.5, 0.5), Some(0.0));
        assert_eq!(height(&ts, 0.75, 0.25), Some(0.0));
        assert_eq!(height(&ts, 0.1, 0.1), None);
        assert_eq!(height(&ts, 0.9, 0.5), None);
    };
    brep(false);
    brep(true);
}

#[test]
fn planes_span_their_bounding_or_trim_curves() {
    // A bounded 108 (z = 0) inside its 100 unit circle, and a 144 trimming an unbounded 108
    // by a 142 whose model-space curve is a 102 of four 110 lines around [2, 4]^2.
    let (s, r, w) = load(&[E::sub(100, 0, "0,0,0,1,0,1,0"), E::new(108, 1, "0,0,1,0,1,0,0,0,0")]);
    assert_eq!((r.nurbs_surfaces, r.trimmed_surfaces, r.failed), (1, 1, 0), "{w:?} {r}");
    assert_eq!(s.origins[0].entity, 108);
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    assert_eq!(height(&ts, 0.0, 0.0), Some(0.0));
    assert_eq!(height(&ts, 0.95, 0.0), Some(0.0));
    assert_eq!(height(&ts, 1.05, 0.0), None);
    assert_eq!(height(&ts, 0.72, 0.72), None);

    let (s, r, w) = load(&[
        E::sub(108, 0, "0,0,1,0,0,0,0,0,0"),
        E::sub(110, 0, "2,2,0,4,2,0"),
        E::sub(110, 0, "4,2,0,4,4,0"),
        E::sub(110, 0, "4,4,0,2,4,0"),
        E::sub(110, 0, "2,4,0,2,2,0"),
        E::sub(102, 0, "4,3,5,7,9"),
        E::sub(142, 0, "0,1,0,11,2"),
        E::new(144, 0, "1,1,0,13"),
    ]);
    assert_eq!((r.nurbs_surfaces, r.trimmed_surfaces, r.failed), (1, 1, 0), "{w:?} {r}");
    let ts = TraceScene::build(&s, &GeometrySettings::default());
    assert_eq!(height(&ts, 3.0, 3.0), Some(0.0));
    assert_eq!(height(&ts, 3.9, 2.1), Some(0.0));
    assert_eq!(height(&ts, 1.0, 1.0), None);
    assert_eq!(height(&ts, 4.2, 3.0), None);
    // An unbounded plane on its own has no extent: a warning naming it, not a panic.
    let (_, r, w) = load(&[E::new(108, 0, "0,0,1,0,0,0,0,0,0"), E::new(128, 0, SQUARE)]);
    assert_eq!(r.failed, 1);
    assert!(w.iter().any(|m| m.contains("108 at D 1") && m.contains("extent")), "{w:?}");
}

#[test]
fn singular_huge_or_non_finite_placements_are_named_and_skipped() {
    // The square placed by a zero 124 (it drove the tolerance to 0: 229,393 patches, 75 s), by a
    // 124 with a 1e308 entry (max error inf), and by a 408 scaling by 1e200; a good square kept.
    let with = |xf: i64| {
        let mut e = E::new(128, 0, SQUARE);
        e.transform = xf;
        e
    };
    let (s, r, w) = load(&[
        with(3),
        E::sub(124, 0, "0,0,0,0,0,0,0,0,0,0,0,0"),
        with(7),
        E::sub(124, 0, "1e308,0,0,0,0,1,0,0,0,0,1,0"),
        E::new(128, 0, SQUARE),
        E::sub(128, 0, SQUARE),
        E::sub(308, 0, "0,3Hsq,1,11"),
        E::new(408, 0, "13,0,0,0,1e200"),
    ]);
    assert_eq!(r.nurbs_surfaces, 1, "{w:?} {r}");
    assert!(w.iter().any(|m| m.contains("124 at D 3") && m.contains("singular")), "{w:?}");
    assert!(w.iter().any(|m| m.contains("124 at D 7") && m.contains("scales by 1e308")), "{w:?}");
    assert!(w.iter().any(|m| m.contains("408 at D 15") && m.contains("scales by 1e200")), "{w:?}");
    assert!(r.tolerance > 0.0 && r.tolerance.is_finite(), "{r}");
    let b = s.bounds();
    assert!((b.max - DVec3::new(1.0, 1.0, 0.0)).length() < 1e-12, "{b:?}");
}

#[test]
fn a_surface_far_away_is_refused_instead_of_coarsening_the_model() {
    // One surface at 1e300 made the diagonal, and the tolerance that follows it, absurd.
    let far = SQUARE.replacen("0,0,0,1,0,0", "1e300,0,0,1,0,0", 1);
    let (s, r, w) = load(&[E::new(128, 0, SQUARE), E::new(128, 0, &far)]);
    assert_eq!(r.nurbs_surfaces, 1, "{w:?} {r}");
    assert!(w.iter().any(|m| m.contains("D 3") && m.contains("coordinates beyond 1e15")), "{w:?}");
    assert!((s.bounds().max - DVec3::new(1.0, 1.0, 0.0)).length() < 1e-12);
    assert!(r.tolerance < 1e-3, "{r}");
}

#[test]
fn a_surface_far_but_within_range_leaves_the_tolerance_to_the_rest() {
    // Three unit squares and one moved to 1e14 (a coordinate still allowed): the diagonal,
    // and every tolerance that follows it, come from the three, with a warning naming it.
    let at = |x: &str| SQUARE.replacen("0,0,0,1,0,0", &format!("{x},0,0,1,0,0"), 1);
    let (s, r, w) = load(&[
        E::new(128, 0, SQUARE),
        E::new(128, 0, &at("0.5")),
        E::new(128, 0, &at("0.25")),
        E::new(128, 0, &at("1e14")),
    ]);
    assert_eq!(r.nurbs_surfaces, 4, "{w:?} {r}");
    assert!(w.iter().any(|m| m.contains("128 at D 7") && m.contains("from the rest of the model")), "{w:?}");
    assert!(r.diagonal < 3.0, "{r}");
    assert!(s.bounds().max.x > 1e13, "the far surface is still traced");
}
