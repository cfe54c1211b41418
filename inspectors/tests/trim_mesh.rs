//! The trimming view's triangulation covers exactly the trimmed region: its area against the
//! exact area (Green's theorem on the cubic loops, checked against pi r^2), point by point
//! against the renderer's classifier away from the curves, on nested, touching, crossing and
//! repaired loops, and on the trimmed surface of a real IGES file against dense sampling.

use std::f64::consts::PI;
use std::path::Path;

use glam::DVec2;
use inspectors::trim_mesh::{DEFAULT_TOLERANCE, TrimMesh, segment_area};
use renderer::trim::grid::{TrimGrid, TrimGridSettings};
use renderer::trim::{TrimLoop, TrimSegment, TrimSurface};

fn v(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

/// The exact area enclosed by a loop of cubic segments (absolute).
fn loop_area(l: &TrimLoop) -> f64 {
    l.segments.iter().map(segment_area).sum::<f64>().abs()
}

fn build(surface: &TrimSurface) -> (TrimGrid, TrimMesh) {
    let grid = TrimGrid::build(surface, &TrimGridSettings::default());
    let mesh = TrimMesh::build(surface, &grid, DEFAULT_TOLERANCE);
    (grid, mesh)
}

fn in_triangle(q: DVec2, [a, b, c]: &[DVec2; 3]) -> bool {
    let d1 = (*b - *a).perp_dot(q - *a);
    let d2 = (*c - *b).perp_dot(q - *b);
    let d3 = (*a - *c).perp_dot(q - *c);
    (d1 >= 0.0 && d2 >= 0.0 && d3 >= 0.0) || (d1 <= 0.0 && d2 <= 0.0 && d3 <= 0.0)
}

/// Random points farther than `margin` from every loop's polyline: the mesh covers them
/// exactly when the classifier keeps them.
fn assert_covers_pointwise(grid: &TrimGrid, mesh: &TrimMesh, margin: f64, seed: u64) {
    let mut s = seed;
    let (lo, hi) = (mesh.lo, mesh.hi);
    let near = |q: DVec2| {
        mesh.loops.iter().any(|l| {
            let n = l.points.len();
            (0..n).any(|i| {
                let (a, b) = (l.points[i], l.points[(i + 1) % n]);
                let t = ((q - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                (a + (b - a) * t - q).length() < margin
            })
        })
    };
    let mut checked = 0;
    for _ in 0..1500 {
        let q = lo + (hi - lo) * v(lcg(&mut s), lcg(&mut s));
        if near(q) {
            continue;
        }
        let covered = mesh.triangles.iter().any(|t| in_triangle(q, t));
        assert_eq!(covered, grid.contains(q), "point {q}");
        checked += 1;
    }
    assert!(checked > 1000, "{checked}");
}

#[test]
fn triangulation_area_of_a_square_with_a_circular_hole() {
    let hole = TrimLoop::circle(v(0.5, 0.5), 0.3);
    // The cubic circle is within 2.7e-4 r of the true one: its area within 6e-4 of pi r^2.
    let a_hole = loop_area(&hole);
    assert!((a_hole - PI * 0.09).abs() < 6e-4 * PI * 0.09, "{a_hole}");
    let surface = TrimSurface { loops: vec![TrimLoop::rect(v(0.0, 0.0), v(1.0, 1.0)), hole] };
    let (grid, mesh) = build(&surface);
    let exact = 1.0 - a_hole;
    let area = mesh.area();
    assert!((area - exact).abs() < 0.01 * exact, "area {area} vs exact {exact}");
    // In fact far better: the flattening's sag only.
    assert!((area - exact).abs() < 1e-3 * exact, "area {area} vs exact {exact}");
    assert!((mesh.exact_area() - exact).abs() < 1e-12, "{}", mesh.exact_area());
    assert_eq!(mesh.loops.len(), 2);
    assert!(mesh.loops[0].is_outer() && !mesh.loops[1].is_outer());
    assert!(mesh.loops[0].is_ccw() && mesh.loops[1].is_ccw());
    assert!(mesh.warnings.is_empty(), "{:?}", mesh.warnings);
    assert_covers_pointwise(&grid, &mesh, 10.0 * mesh.tolerance, 1);
}

#[test]
fn triangulation_area_of_nested_loops() {
    // A square with a hole, an island in the hole (clockwise, as files often have them),
    // a square hole of its own, and a hole in the island.
    let loops = vec![
        TrimLoop::rect(v(0.0, 0.0), v(4.0, 3.0)),
        TrimLoop::circle_arcs(v(2.0, 1.5), 1.2, 5).reversed(),
        TrimLoop::circle_arcs(v(2.0, 1.5), 0.8, 3).reversed(),
        TrimLoop::circle(v(2.0, 1.5), 0.3),
        TrimLoop::rect(v(0.2, 0.2), v(0.6, 0.9)).reversed(),
    ];
    let exact = 12.0 - loop_area(&loops[1]) + loop_area(&loops[2]) - loop_area(&loops[3]) - 0.4 * 0.7;
    let surface = TrimSurface { loops };
    let (grid, mesh) = build(&surface);
    let area = mesh.area();
    assert!((area - exact).abs() < 0.01 * exact, "area {area} vs exact {exact}");
    assert!((mesh.exact_area() - exact).abs() < 1e-9, "{} vs {exact}", mesh.exact_area());
    let depth: Vec<usize> = mesh.loops.iter().map(|l| l.depth).collect();
    assert_eq!(depth, [0, 1, 2, 3, 1]);
    let ccw: Vec<bool> = mesh.loops.iter().map(|l| l.is_ccw()).collect();
    assert_eq!(ccw, [true, false, false, true, false]);
    assert_covers_pointwise(&grid, &mesh, 10.0 * mesh.tolerance, 2);
}

#[test]
fn touching_crossing_and_repaired_loops_never_panic() {
    let sq = |x0: f64, y0: f64, x1: f64, y1: f64| TrimLoop::rect(v(x0, y0), v(x1, y1));
    // Two holes touching along an edge and at a corner; two crossing outer loops (even-odd:
    // the overlap is cut away); a loop with a duplicate point, a zero-length segment and a gap.
    let mut messy = sq(5.0, 0.0, 6.0, 1.0);
    messy.segments.insert(1, TrimSegment::line(v(6.0, 0.0), v(6.0, 0.0)));
    messy.segments[2].p[0] = v(6.0, 1e-3);
    let cases: Vec<(TrimSurface, f64)> = vec![
        (
            TrimSurface {
                loops: vec![
                    sq(0.0, 0.0, 3.0, 3.0),
                    sq(0.5, 0.5, 1.5, 1.5),
                    sq(1.5, 0.5, 2.5, 1.5),
                    sq(0.5, 1.5, 1.5, 2.5),
                ],
            },
            9.0 - 3.0,
        ),
        (TrimSurface { loops: vec![sq(0.0, 0.0, 2.0, 2.0), sq(1.0, 1.0, 3.0, 3.0)] }, 6.0),
        (TrimSurface { loops: vec![TrimLoop::circle(v(0.0, 0.0), 1.0), TrimLoop::circle(v(1.2, 0.0), 1.0)] }, {
            // Two unit discs 1.2 apart, minus twice their lens.
            let d: f64 = 1.2;
            let lens = 2.0 * (d / 2.0).acos() - d / 2.0 * (4.0 - d * d).sqrt();
            2.0 * PI - 2.0 * lens
        }),
        (TrimSurface { loops: vec![messy] }, 1.0),
        // Rounding noise far below spade's smallest coordinate (as in OCC's bottle.igs).
        (
            TrimSurface {
                loops: vec![TrimLoop::polygon(&[v(0.0, 0.0), v(1.57, 0.0), v(1.57, 6.13), v(-4.6e-46, 6.13)])],
            },
            1.57 * 6.13,
        ),
    ];
    for (k, (surface, exact)) in cases.iter().enumerate() {
        let (grid, mesh) = build(surface);
        let area = mesh.area();
        assert!((area - exact).abs() < 0.01 * exact, "case {k}: area {area} vs {exact}; {:?}", mesh.warnings);
        assert_covers_pointwise(&grid, &mesh, 1e-3 * (mesh.hi - mesh.lo).length(), 3 + k as u64);
    }
    // Nothing usable: an empty mesh, no panic.
    let nan = TrimSurface { loops: vec![TrimLoop::polygon(&[v(0.0, 0.0), v(f64::NAN, 1.0), v(1.0, 1.0)])] };
    let (_, mesh) = build(&nan);
    assert!(mesh.triangles.is_empty() && !mesh.warnings.is_empty(), "{mesh:?}");
}

#[test]
fn real_iges_trimmed_surfaces_match_dense_sampling() {
    // The blade root's one trimmed surface, and the bracket's 73 (up to 9 loops each: holes,
    // slots, a pocket).
    for (name, n, count) in [("bladex_root.iges", 800, 1), ("bracket.iges", 300, 73)] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/iges").join(name);
        let r = import::iges::load_iges(&path, &import::iges::Options::default()).expect("model loads");
        assert_eq!(r.scene.trim_surfaces.len(), count, "{name}");
        let mut worst = 0.0f64;
        for (k, surface) in r.scene.trim_surfaces.iter().enumerate() {
            let (grid, mesh) = build(surface);
            assert!(!mesh.triangles.is_empty(), "{name} surface {k}: {:?}", mesh.warnings);
            // The kept area by sampling the classifier at n x n cell centres.
            let (lo, hi) = (mesh.lo, mesh.hi);
            let d = (hi - lo) / n as f64;
            let mut kept = 0usize;
            for j in 0..n {
                for i in 0..n {
                    kept += grid.contains(lo + d * v(i as f64 + 0.5, j as f64 + 0.5)) as usize;
                }
            }
            let sampled = kept as f64 * d.x * d.y;
            let area = mesh.area();
            worst = worst.max((area - sampled).abs() / sampled);
            assert!((area - sampled).abs() < 0.01 * sampled, "{name} surface {k}: area {area} vs sampled {sampled}");
        }
        println!("{name}: worst relative area difference {worst:.2e}");
    }
}
