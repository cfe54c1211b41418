//! Rational Bézier pieces of any degree to the renderer's patches, and curve pieces to trim
//! segments (exact; fitted cubics only where the renderer cannot take the degree).
//!
//! - Polynomial pieces of degree <= 3: exact degree elevation to bicubics (the fast path).
//! - [`Conversion::Exact`] (the default): every other piece as the rational Bézier patch it is.
//! - [`Conversion::Bicubic`] (the paper's pipeline, for comparison): rational pieces, or
//!   degree above 3, become the bicubic interpolating the piece at the 4 x 4 grid
//!   `{0, 1/3, 2/3, 1}^2` (corners and edge curves shared with neighbours that are split the
//!   same way), checked against the piece on a 6 x 6 grid of points between the nodes and split
//!   in four until that error is under half the tolerance (at most depth 6). Curves likewise.
//!
//! The importer measures the final error independently against the original NURBS.

use glam::{DVec2, DVec3};
use renderer::geometry::bezier_patch::BezierPatch;
use renderer::geometry::patch::Patch;
use renderer::geometry::rational_patch::{MAX_DEGREE, RationalPatch};
use renderer::trim::TrimSegment;

use super::nurbs::{CurvePiece, H, SurfacePiece, project};

const MAX_DEPTH: usize = 6;

/// How surfaces become patches.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Conversion {
    /// The surface in the file: exact rational Bézier pieces of its own degree.
    #[default]
    Exact,
    /// The paper's bicubic patches, fitted within the import tolerance.
    Bicubic,
}

/// A converted patch and its `(s, t)` rectangle in the surface's domain.
#[derive(Clone, Debug)]
pub struct Converted {
    pub patch: Patch,
    pub s: [f64; 2],
    pub t: [f64; 2],
    /// `s`, `t` is the angle of an exact arc ([`renderer::trim::PatchTrim::angular`]).
    pub angular: [bool; 2],
}

impl Converted {
    /// The surface parameters of the patch's `(u, v)`.
    pub fn st(&self, u: f64, v: f64) -> DVec2 {
        DVec2::new(renderer::trim::along(self.s, self.angular[0], u), renderer::trim::along(self.t, self.angular[1], v))
    }
}

#[derive(Clone, Copy, Debug, Default)]
pub struct ConvertStats {
    pub exact_pieces: usize,
    pub approximated_pieces: usize,
    /// Polynomial pieces of degree above 3, reduced with a guaranteed error bound.
    pub reduced_pieces: usize,
    /// The largest of those bounds (in the surface's own coordinates).
    pub max_bound: f64,
    /// Approximated pieces that hit the depth limit above the tolerance.
    pub unmet: usize,
}

/// The Bernstein basis of degree `n` (at most the renderer's, as the reader checks) at `t`.
fn bernstein(n: usize, t: f64) -> Vec<f64> {
    let mut b = [0.0; MAX_DEGREE + 1];
    renderer::geometry::bernstein::bernstein(n, t, &mut b);
    b[..=n].to_vec()
}

/// The rational piece at local `(u, v)` in `[0, 1]^2`.
pub fn eval_piece(p: &SurfacePiece, u: f64, v: f64) -> DVec3 {
    let (bu, bv) = (bernstein(p.deg[0], u), bernstein(p.deg[1], v));
    let mut h = [0.0; 4];
    for (j, wv) in bv.iter().enumerate() {
        for (i, wu) in bu.iter().enumerate() {
            let q = p.pts[i + (p.deg[0] + 1) * j];
            for (hc, qc) in h.iter_mut().zip(q) {
                *hc += qc * wu * wv;
            }
        }
    }
    project(h)
}

fn eval_curve(p: &CurvePiece, t: f64) -> DVec2 {
    let b = bernstein(p.pts.len() - 1, t);
    let mut h = [0.0; 4];
    for (q, w) in p.pts.iter().zip(b) {
        for (hc, qc) in h.iter_mut().zip(q) {
            *hc += qc * w;
        }
    }
    DVec2::new(h[0], h[1]) / h[3]
}

/// Raises a Bézier control polygon by one degree (exact).
pub fn elevate<T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>>(p: &[T]) -> Vec<T> {
    let n = p.len() - 1;
    let mut q = Vec::with_capacity(n + 2);
    q.push(p[0]);
    for i in 1..=n {
        let a = i as f64 / (n + 1) as f64;
        q.push(p[i - 1] * a + p[i] * (1.0 - a));
    }
    q.push(p[n]);
    q
}

fn to_cubic<T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>>(p: &[T]) -> Vec<T> {
    let mut q = p.to_vec();
    while q.len() < 4 {
        q = elevate(&q);
    }
    q
}

fn polynomial(pts: &[H]) -> bool {
    let w = pts[0][3];
    pts.iter().all(|q| (q[3] - w).abs() <= 1e-12 * w.abs())
}

/// Inverse of `M[a][i] = B_i(a / 3)`.
fn interp_inverse() -> [[f64; 4]; 4] {
    let mut m = [[0.0; 8]; 4];
    for (a, row) in m.iter_mut().enumerate() {
        let b = bernstein(3, a as f64 / 3.0);
        row[..4].copy_from_slice(&b);
        row[4 + a] = 1.0;
    }
    for c in 0..4 {
        let piv = (c..4).max_by(|&x, &y| m[x][c].abs().total_cmp(&m[y][c].abs())).unwrap_or(c);
        m.swap(c, piv);
        let d = m[c][c];
        for x in m[c].iter_mut() {
            *x /= d;
        }
        let pivot_row = m[c];
        for (r, row) in m.iter_mut().enumerate() {
            if r != c {
                let f = row[c];
                for (x, p) in row.iter_mut().zip(pivot_row) {
                    *x -= f * p;
                }
            }
        }
    }
    let mut inv = [[0.0; 4]; 4];
    for r in 0..4 {
        inv[r].copy_from_slice(&m[r][4..]);
    }
    inv
}

/// The bicubic interpolating `f` at the 4 x 4 grid of thirds.
fn interpolate(f: &dyn Fn(f64, f64) -> DVec3, mi: &[[f64; 4]; 4]) -> BezierPatch {
    let mut fv = [[DVec3::ZERO; 4]; 4];
    for (b, row) in fv.iter_mut().enumerate() {
        for (a, x) in row.iter_mut().enumerate() {
            *x = f(a as f64 / 3.0, b as f64 / 3.0);
        }
    }
    let mut tmp = [[DVec3::ZERO; 4]; 4]; // tmp[b][i] = sum_a F[b][a] Mi[i][a]
    for b in 0..4 {
        for i in 0..4 {
            tmp[b][i] = (0..4).map(|a| fv[b][a] * mi[i][a]).sum();
        }
    }
    let mut cp = [DVec3::ZERO; 16];
    for j in 0..4 {
        for i in 0..4 {
            cp[4 * j + i] = (0..4).map(|b| tmp[b][i] * mi[j][b]).sum();
        }
    }
    BezierPatch::new(cp)
}

/// Converts one piece, appending its patches (local sub-rectangles mapped to `(s, t)`); fails
/// only on a control net the renderer cannot trace (a non-finite point).
pub fn piece_to_patches(
    piece: &SurfacePiece,
    conversion: Conversion,
    tol: f64,
    out: &mut Vec<Converted>,
    stats: &mut ConvertStats,
) -> Result<(), String> {
    let [p, q] = piece.deg;
    if conversion == Conversion::Exact && !(p <= 3 && q <= 3 && polynomial(&piece.pts)) {
        let cp = piece.pts.iter().map(|h| glam::DVec4::from_array(*h)).collect();
        let patch = RationalPatch::new(piece.deg, cp).map_err(|e| e.to_string())?;
        out.push(Converted { patch: patch.into(), s: piece.s, t: piece.t, angular: [false; 2] });
        stats.exact_pieces += 1;
        return Ok(());
    }
    piece_to_bicubic(piece, tol, out, stats);
    Ok(())
}

/// Converts one piece to bicubics (exact for polynomials of degree <= 3, else fitted).
pub fn piece_to_bicubic(piece: &SurfacePiece, tol: f64, out: &mut Vec<Converted>, stats: &mut ConvertStats) {
    let [p, q] = piece.deg;
    if p <= 3 && q <= 3 && polynomial(&piece.pts) {
        let w = piece.pts[0][3];
        let grid: Vec<DVec3> = piece.pts.iter().map(|h| project([h[0], h[1], h[2], w])).collect();
        let rows: Vec<Vec<DVec3>> = (0..=q).map(|j| to_cubic(&grid[(p + 1) * j..(p + 1) * (j + 1)])).collect();
        let mut cp = [DVec3::ZERO; 16];
        for i in 0..4 {
            let col: Vec<DVec3> = rows.iter().map(|r| r[i]).collect();
            for (j, x) in to_cubic(&col).into_iter().enumerate() {
                cp[4 * j + i] = x;
            }
        }
        out.push(Converted { patch: BezierPatch::new(cp).into(), s: piece.s, t: piece.t, angular: [false; 2] });
        stats.exact_pieces += 1;
        return;
    }
    stats.approximated_pieces += 1;
    if polynomial(&piece.pts) {
        stats.reduced_pieces += 1;
        let w = piece.pts[0][3];
        let grid: Vec<DVec3> = piece.pts.iter().map(|h| project([h[0], h[1], h[2], w])).collect();
        reduce(&grid, [p, q], [0.0, 1.0], [0.0, 1.0], piece, tol, 0, out, stats);
        return;
    }
    let (ds, dt) = (piece.s[1] - piece.s[0], piece.t[1] - piece.t[0]);
    let f = |s: f64, t: f64| eval_piece(piece, (s - piece.s[0]) / ds, (t - piece.t[0]) / dt);
    fit(&f, piece.s, piece.t, tol, 0, out, stats);
}

/// The control polygon of the Bézier curve `p` restricted to `[a, b]` (de Casteljau twice).
fn restrict<T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>>(p: &[T], a: f64, b: f64) -> Vec<T> {
    // Right part from a, then the left part of that up to (b - a) / (1 - a).
    let split = |p: &[T], t: f64, left: bool| -> Vec<T> {
        let mut work = p.to_vec();
        let n = p.len();
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            out.push(if left { work[0] } else { work[n - 1 - k] });
            for i in 0..n - 1 - k {
                work[i] = work[i] * (1.0 - t) + work[i + 1] * t;
            }
        }
        if !left {
            out.reverse();
        }
        out
    };
    let right = if a > 0.0 { split(p, a, false) } else { p.to_vec() };
    if b < 1.0 { split(&right, (b - a) / (1.0 - a), true) } else { right }
}

/// Degree reduction of a polynomial piece of degree `deg` (control grid `grid`, `i` along u)
/// over its local `[u0, u1] x [v0, v1]`: the bicubic interpolating it at the grid of thirds,
/// with the guaranteed bound `max |P_ij - E_ij|`, where `E` is the bicubic elevated to the
/// piece's degree (the difference of two Bézier surfaces of one degree is a Bézier surface
/// whose values lie in the convex hull of its control points); split in four while the bound
/// exceeds `tol`.
#[allow(clippy::too_many_arguments)]
fn reduce(
    grid: &[DVec3],
    deg: [usize; 2],
    u: [f64; 2],
    v: [f64; 2],
    piece: &SurfacePiece,
    tol: f64,
    depth: usize,
    out: &mut Vec<Converted>,
    stats: &mut ConvertStats,
) {
    let [p, q] = deg;
    let (pd, qd) = (p.max(3), q.max(3));
    // The sub-piece's control grid at degree (pd, qd).
    let rows: Vec<Vec<DVec3>> = (0..=q)
        .map(|j| {
            let mut r = restrict(&grid[(p + 1) * j..(p + 1) * (j + 1)], u[0], u[1]);
            while r.len() < pd + 1 {
                r = elevate(&r);
            }
            r
        })
        .collect();
    let mut sub = vec![DVec3::ZERO; (pd + 1) * (qd + 1)];
    for i in 0..=pd {
        let mut c = restrict(&rows.iter().map(|r| r[i]).collect::<Vec<_>>(), v[0], v[1]);
        while c.len() < qd + 1 {
            c = elevate(&c);
        }
        for (j, x) in c.into_iter().enumerate() {
            sub[i + (pd + 1) * j] = x;
        }
    }
    let local = SurfacePiece {
        deg: [pd, qd],
        pts: sub.iter().map(|x| [x.x, x.y, x.z, 1.0]).collect(),
        s: [0.0, 1.0],
        t: [0.0, 1.0],
    };
    let patch = interpolate(&|a, b| eval_piece(&local, a, b), &interp_inverse());
    // Elevate the bicubic to (pd, qd) and compare control points.
    let erows: Vec<Vec<DVec3>> = (0..4)
        .map(|j| {
            let mut r = patch.cp[4 * j..4 * j + 4].to_vec();
            while r.len() < pd + 1 {
                r = elevate(&r);
            }
            r
        })
        .collect();
    let mut bound: f64 = 0.0;
    for i in 0..=pd {
        let mut c: Vec<DVec3> = erows.iter().map(|r| r[i]).collect();
        while c.len() < qd + 1 {
            c = elevate(&c);
        }
        for (j, x) in c.into_iter().enumerate() {
            bound = bound.max((x - sub[i + (pd + 1) * j]).length());
        }
    }
    if bound > tol && depth < MAX_DEPTH {
        let (um, vm) = ((u[0] + u[1]) / 2.0, (v[0] + v[1]) / 2.0);
        for (uu, vv) in
            [([u[0], um], [v[0], vm]), ([um, u[1]], [v[0], vm]), ([u[0], um], [vm, v[1]]), ([um, u[1]], [vm, v[1]])]
        {
            reduce(grid, deg, uu, vv, piece, tol, depth + 1, out, stats);
        }
        return;
    }
    if bound > tol {
        stats.unmet += 1;
    }
    stats.max_bound = stats.max_bound.max(bound);
    let map = |r: [f64; 2], d: [f64; 2]| [d[0] + (d[1] - d[0]) * r[0], d[0] + (d[1] - d[0]) * r[1]];
    out.push(Converted { patch: patch.into(), s: map(u, piece.s), t: map(v, piece.t), angular: [false; 2] });
}

/// Fits bicubics to `f` over `[s0, s1] x [t0, t1]` (surface parameters), splitting in four
/// until the error between the interpolation nodes is under half of `tol`.
pub fn fit(
    f: &dyn Fn(f64, f64) -> DVec3,
    s: [f64; 2],
    t: [f64; 2],
    tol: f64,
    depth: usize,
    out: &mut Vec<Converted>,
    stats: &mut ConvertStats,
) {
    let mi = interp_inverse();
    let g = |a: f64, b: f64| f(s[0] + (s[1] - s[0]) * a, t[0] + (t[1] - t[0]) * b);
    let patch = interpolate(&g, &mi);
    let mut err: f64 = 0.0;
    for b in 0..6 {
        for a in 0..6 {
            let (x, y) = ((a as f64 + 0.5) / 6.0, (b as f64 + 0.5) / 6.0);
            err = err.max((patch.eval(x, y) - g(x, y)).length());
        }
    }
    // Half the tolerance between the nodes, so the independent denser measurement stays under it.
    if err > 0.5 * tol && depth < MAX_DEPTH {
        let (sm, tm) = ((s[0] + s[1]) / 2.0, (t[0] + t[1]) / 2.0);
        for (ss, tt) in
            [([s[0], sm], [t[0], tm]), ([sm, s[1]], [t[0], tm]), ([s[0], sm], [tm, t[1]]), ([sm, s[1]], [tm, t[1]])]
        {
            fit(f, ss, tt, tol, depth + 1, out, stats);
        }
        return;
    }
    if err > tol {
        stats.unmet += 1;
    }
    out.push(Converted { patch: patch.into(), s, t, angular: [false; 2] });
}

/// Converts one curve piece to its exact trim segment (a rational Bézier curve of the piece's
/// own degree), with the curve parameter range it covers.
pub fn curve_to_segments(piece: &CurvePiece, tol: f64, out: &mut Vec<(TrimSegment, [f64; 2])>) {
    let pts: Vec<DVec2> = piece.pts.iter().map(|h| DVec2::new(h[0], h[1]) / h[3]).collect();
    let weights: Vec<f64> = piece.pts.iter().map(|h| h[3]).collect();
    match TrimSegment::rational(&pts, &weights) {
        Some(s) if s.is_finite() => out.push((s, piece.span)),
        // Weights are checked on reading: only a degree beyond the renderer's is fitted.
        _ => curve_approx(piece, [0.0, 1.0], tol, 0, out),
    }
}

fn curve_approx(piece: &CurvePiece, r: [f64; 2], tol: f64, depth: usize, out: &mut Vec<(TrimSegment, [f64; 2])>) {
    let [a, b] = piece.span;
    let mut segs = Vec::new();
    fit_curve(&|x| eval_curve(piece, x), r, tol, depth, &mut segs);
    out.extend(segs.into_iter().map(|(seg, [x0, x1])| (seg, [a + (b - a) * x0, a + (b - a) * x1])));
}

/// Cubic segments within `tol` of the curve `f` over `span` (interpolating it at thirds,
/// checked at 12 points between, halved until under half the tolerance), each with the
/// parameter range it covers.
pub fn fit_curve(
    f: &dyn Fn(f64) -> DVec2,
    r: [f64; 2],
    tol: f64,
    depth: usize,
    out: &mut Vec<(TrimSegment, [f64; 2])>,
) {
    let g = |x: f64| f(r[0] + (r[1] - r[0]) * x);
    let mi = interp_inverse();
    let fv = [g(0.0), g(1.0 / 3.0), g(2.0 / 3.0), g(1.0)];
    let c: Vec<DVec2> = (0..4).map(|i| (0..4).map(|a| fv[a] * mi[i][a]).sum()).collect();
    let seg = TrimSegment::cubic(c[0], c[1], c[2], c[3]);
    let err = (0..12).map(|k| (k as f64 + 0.5) / 12.0).map(|x| (seg.eval(x) - g(x)).length()).fold(0.0, f64::max);
    if err > 0.5 * tol && depth < 12 {
        let m = (r[0] + r[1]) / 2.0;
        fit_curve(f, [r[0], m], tol, depth + 1, out);
        fit_curve(f, [m, r[1]], tol, depth + 1, out);
    } else {
        out.push((seg, r));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elevation_is_exact_and_interpolation_converges() {
        // A polynomial biquadratic: elevation reproduces it exactly.
        let pts: Vec<H> = (0..9).map(|k| [(k % 3) as f64, (k / 3) as f64, ((k * 7) % 5) as f64, 1.0]).collect();
        let piece = SurfacePiece { deg: [2, 2], pts, s: [0.0, 1.0], t: [2.0, 3.0] };
        let (mut out, mut st) = (Vec::new(), ConvertStats::default());
        piece_to_bicubic(&piece, 1e-6, &mut out, &mut st);
        assert_eq!((out.len(), st.exact_pieces), (1, 1));
        for (u, v) in [(0.1, 0.7), (0.5, 0.5), (0.9, 0.2)] {
            assert!((out[0].patch.eval(u, v) - eval_piece(&piece, u, v)).length() < 1e-13);
        }
        // A rational quarter cylinder: approximated to the tolerance.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let arc = [[1.0, 0.0, 0.0, 1.0], [h, h, 0.0, h], [0.0, 1.0, 0.0, 1.0]];
        let pts: Vec<H> = (0..2).flat_map(|j| arc.map(|a| [a[0], a[1], j as f64 * a[3], a[3]])).collect();
        let piece = SurfacePiece { deg: [2, 1], pts, s: [0.0, 1.0], t: [0.0, 1.0] };
        let (mut out, mut st) = (Vec::new(), ConvertStats::default());
        piece_to_bicubic(&piece, 1e-6, &mut out, &mut st);
        assert_eq!((st.approximated_pieces, st.unmet), (1, 0));
        for c in &out {
            let p = c.patch.eval(0.37, 0.61);
            assert!((p.truncate().length() - 1.0).abs() < 1e-6, "{p}");
        }
    }

    #[test]
    fn degree_reduction_bound_holds_and_meets_the_tolerance() {
        // A polynomial 5 x 4 piece with wavy control points.
        let pts: Vec<H> = (0..30)
            .map(|k| {
                let (i, j) = ((k % 6) as f64, (k / 6) as f64);
                [i, j, (1.7 * i).sin() * (1.3 * j).cos() + 0.1 * i * j, 1.0]
            })
            .collect();
        let piece = SurfacePiece { deg: [5, 4], pts, s: [2.0, 4.0], t: [0.0, 0.5] };
        for tol in [1e-2, 1e-4, 1e-6] {
            let (mut out, mut st) = (Vec::new(), ConvertStats::default());
            piece_to_bicubic(&piece, tol, &mut out, &mut st);
            assert_eq!((st.reduced_pieces, st.unmet), (1, 0));
            assert!(st.max_bound <= tol, "bound {} over {tol}", st.max_bound);
            // The bound really bounds: the dense error of every patch is below it.
            let mut dense: f64 = 0.0;
            for c in &out {
                for b in 0..=20 {
                    for a in 0..=20 {
                        let (u, v) = (a as f64 / 20.0, b as f64 / 20.0);
                        let s = (c.s[0] + (c.s[1] - c.s[0]) * u - 2.0) / 2.0;
                        let t = (c.t[0] + (c.t[1] - c.t[0]) * v) / 0.5;
                        dense = dense.max((c.patch.eval(u, v) - eval_piece(&piece, s, t)).length());
                    }
                }
            }
            assert!(dense <= st.max_bound * (1.0 + 1e-9) + 1e-14, "dense {dense} above the bound {}", st.max_bound);
        }
    }

    #[test]
    fn rational_trim_curve_is_exact() {
        // A rational quadratic quarter circle of radius 2 over the knot span [1, 3].
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let pts = vec![[2.0, 0.0, 0.0, 1.0], [2.0 * h, 2.0 * h, 0.0, h], [0.0, 2.0, 0.0, 1.0]];
        let piece = CurvePiece { pts, span: [1.0, 3.0] };
        let mut out = Vec::new();
        curve_to_segments(&piece, 1e-7, &mut out);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].1, [1.0, 3.0]);
        for k in 0..=100 {
            let r = out[0].0.eval(k as f64 / 100.0).length();
            assert!((r - 2.0).abs() < 1e-15, "radius {r}");
        }
    }

    #[test]
    fn fitted_curves_meet_the_tolerance() {
        let f = |x: f64| DVec2::new(x.cos(), x.sin()) * 2.0;
        let mut out = Vec::new();
        fit_curve(&f, [0.0, 1.5], 1e-7, 0, &mut out);
        assert!(out.len() > 1 && out.len() < 64, "{} segments", out.len());
        for (seg, [a, b]) in &out {
            for k in 0..=10 {
                let x = k as f64 / 10.0;
                assert!((seg.eval(x) - f(a + (b - a) * x)).length() < 1e-7);
            }
        }
        for w in out.windows(2) {
            assert_eq!(w[0].1[1], w[1].1[0]);
            assert!((w[0].0.end() - w[1].0.start()).length() < 1e-15, "segments meet");
        }
    }
}
