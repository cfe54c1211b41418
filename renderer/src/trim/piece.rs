//! Monotone pieces: trim segments split at their `s` and `t` extrema, so each piece crosses
//! any horizontal or vertical line at most once and its bounding box is the box of its two
//! endpoints. Crossings are found by safeguarded Newton iteration on the exact curve (as in
//! Nishita et al. 1990 and Martin et al. 2000 for trim curves), not on a polyline: a cubic
//! (the fast path), or a rational Bézier curve of any degree, whose extrema are the roots of
//! `x' w - x w'` isolated by Bernstein subdivision (variation diminishing).

use std::sync::Arc;

use glam::{DVec2, DVec3};

use crate::geometry::rational_patch::binomials;
use crate::trim::{TrimSegment, de_casteljau, eval_cubic, split_homogeneous};

/// A piece monotone in both coordinates, as a cubic (lines keep `line = true` and are solved
/// in closed form), or as the rational curve `exact`.
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    /// The cubic's control points; for an `exact` piece, its endpoints at 0 and 3 (and at 1
    /// and 2).
    pub p: [DVec2; 4],
    /// The box of the endpoints, which bounds the whole piece.
    pub lo: DVec2,
    pub hi: DVec2,
    pub line: bool,
    /// Fat line (Sederberg & Nishita 1990): at height `y` the piece lies at
    /// `x in p0.x + fx[0] (y - p0.y) + [fx[1], fx[2]]`; at abscissa `x`, at
    /// `y in p0.y + fy[0] (x - p0.x) + [fy[1], fy[2]]`. Decides most crossings without
    /// root finding.
    pub fx: [f64; 3],
    pub fy: [f64; 3],
    /// A rational or higher-degree piece: its homogeneous control points `(w x, w y, w)`.
    pub exact: Option<Arc<[DVec3]>>,
}

/// The roots in `(0, 1)` of the derivative of the cubic Bézier with coefficients `c`.
fn extrema(c: [f64; 4], out: &mut Vec<f64>) {
    let (d0, d1, d2) = (c[1] - c[0], c[2] - c[1], c[3] - c[2]);
    let a = d0 - 2.0 * d1 + d2;
    let b = 2.0 * (d1 - d0);
    let cc = d0;
    let scale = d0.abs().max(d1.abs()).max(d2.abs());
    if scale == 0.0 {
        return;
    }
    let mut push = |t: f64| {
        if t > 1e-12 && t < 1.0 - 1e-12 {
            out.push(t);
        }
    };
    if a.abs() <= 1e-14 * scale {
        if b != 0.0 {
            push(-cc / b);
        }
        return;
    }
    let disc = b * b - 4.0 * a * cc;
    if disc < 0.0 {
        return;
    }
    let sq = disc.sqrt();
    // Numerically stable pair of roots.
    let q = -0.5 * (b + b.signum() * sq);
    if q != 0.0 {
        push(q / a);
        push(cc / q);
    } else {
        push(-b / (2.0 * a));
    }
}

/// The cubic `p` restricted to `[t0, t1]` (de Casteljau, twice).
pub fn restrict(p: &[DVec2; 4], t0: f64, t1: f64) -> [DVec2; 4] {
    crate::geometry::bezier_patch::restrict_cubic(*p, t0, t1)
}

impl Piece {
    fn new(p: [DVec2; 4], line: bool) -> Self {
        let mut piece =
            Self { lo: p[0].min(p[3]), hi: p[0].max(p[3]), p, line, fx: [0.0; 3], fy: [0.0; 3], exact: None };
        piece.fit_fat_lines(&p[1..3]);
        piece
    }

    /// A rational piece from its homogeneous control points.
    fn rational(h: Vec<DVec3>) -> Self {
        let q: Vec<DVec2> = h.iter().map(|h| h.truncate() / h.z).collect();
        let (a, b) = (q[0], q[q.len() - 1]);
        let mut piece =
            Self { lo: a.min(b), hi: a.max(b), p: [a, a, b, b], line: false, fx: [0.0; 3], fy: [0.0; 3], exact: None };
        piece.fit_fat_lines(&q[1..q.len() - 1]);
        piece.exact = Some(h.into());
        piece
    }

    /// The chord and the band around it that holds the control polygon (`inner`: its points
    /// between the endpoints), hence the curve.
    fn fit_fat_lines(&mut self, inner: &[DVec2]) {
        let p = self.p;
        let c = p[3] - p[0];
        let len = c.length();
        let slack = 1e-12 * (len + p[0].abs().max_element() + p[3].abs().max_element());
        let (mut d0, mut d1) = (0.0f64, 0.0f64);
        if len > 0.0 && !self.line {
            let n = c.perp() / len;
            for q in inner {
                let d = n.dot(*q - p[0]);
                d0 = d0.min(d);
                d1 = d1.max(d);
            }
        }
        let band = |k: f64, s: f64| -> [f64; 3] {
            if !k.is_finite() || !s.is_finite() {
                return [0.0, f64::NEG_INFINITY, f64::INFINITY];
            }
            let (a, b) = (d0 * s, d1 * s);
            [k, a.min(b) - slack, a.max(b) + slack]
        };
        // n . (q - p0) = d at height y: x = p0.x + (c.x / c.y) (y - p0.y) - d len / c.y.
        self.fx = if c.y != 0.0 { band(c.x / c.y, -len / c.y) } else { [0.0, f64::NEG_INFINITY, f64::INFINITY] };
        self.fy = if c.x != 0.0 { band(c.y / c.x, len / c.x) } else { [0.0, f64::NEG_INFINITY, f64::INFINITY] };
    }

    /// Bounds on where the piece crosses height `y` (for `y` in its range).
    #[inline(always)]
    pub fn x_bounds(&self, y: f64) -> (f64, f64) {
        let x = self.p[0].x + self.fx[0] * (y - self.p[0].y);
        (x + self.fx[1], x + self.fx[2])
    }

    /// Bounds on where the piece crosses abscissa `x` (for `x` in its range).
    #[inline(always)]
    pub fn y_bounds(&self, x: f64) -> (f64, f64) {
        let y = self.p[0].y + self.fy[0] * (x - self.p[0].x);
        (y + self.fy[1], y + self.fy[2])
    }

    /// Where the piece crosses the horizontal line at `y`, for `y` in `[lo.y, hi.y]`.
    #[inline]
    pub fn x_at_y(&self, y: f64) -> f64 {
        self.other_at(1, y)
    }

    /// Where the piece crosses the vertical line at `x`, for `x` in `[lo.x, hi.x]`.
    #[inline]
    pub fn y_at_x(&self, x: f64) -> f64 {
        self.other_at(0, x)
    }

    /// The other coordinate where coordinate `axis` equals `value` (in the piece's range).
    #[inline]
    fn other_at(&self, axis: usize, value: f64) -> f64 {
        let p = &self.p;
        let (c0, c3) = (p[0][axis], p[3][axis]);
        let chord = if c3 != c0 { ((value - c0) / (c3 - c0)).clamp(0.0, 1.0) } else { 0.5 };
        if self.line {
            return if c3 == c0 { p[0][1 - axis] } else { p[0][1 - axis] + (p[3][1 - axis] - p[0][1 - axis]) * chord };
        }
        if let Some(h) = &self.exact {
            let t = solve_bracketed(|t| rational_axis(h, axis, value, t), c3 >= c0, chord);
            let q = de_casteljau(h, t).0;
            return q[1 - axis] / q.z;
        }
        let c = [p[0][axis], p[1][axis], p[2][axis], p[3][axis]];
        if c3 == c0 {
            return eval_cubic(p, 0.5)[1 - axis];
        }
        let t = solve_bracketed(|t| cubic_axis(&c, value, t), c3 >= c0, chord);
        eval_cubic(p, t)[1 - axis]
    }

    /// Whether the piece's crossing of `axis = value` (0: the vertical line `x = value`, 1:
    /// the horizontal line `y = value`; `value` in the piece's range) has its other
    /// coordinate in `[lo, hi)`. Bracketed Newton that stops as soon as the bracket's image
    /// lies on one side of the interval; where it cannot (the crossing within a few ulps of
    /// `lo` or `hi`), the full solve decides, as the cell-centre states were computed.
    #[inline]
    pub fn crossing_in(&self, axis: usize, value: f64, lo: f64, hi: f64) -> bool {
        let p = &self.p;
        let inside = |x: f64| x >= lo && x < hi;
        let (c0, c3) = (p[0][axis], p[3][axis]);
        let span = c3 - c0;
        let t0 = if span != 0.0 { ((value - c0) / span).clamp(0.0, 1.0) } else { 0.5 };
        let ends = (p[0][1 - axis], p[3][1 - axis]);
        let decided = if self.line {
            return inside(p[0][1 - axis] + (p[3][1 - axis] - p[0][1 - axis]) * t0);
        } else if let Some(h) = &self.exact {
            let other = |t: f64| {
                let q = de_casteljau(h, t).0;
                q[1 - axis] / q.z
            };
            bracket_crossing(|t| rational_axis(h, axis, value, t), other, c3 >= c0, t0, ends, lo, hi)
        } else {
            let c = [p[0][axis], p[1][axis], p[2][axis], p[3][axis]];
            let o = [p[0][1 - axis], p[1][1 - axis], p[2][1 - axis], p[3][1 - axis]];
            bracket_crossing(|t| cubic_axis(&c, value, t), |t| bern3(&o, t), c3 >= c0, t0, ends, lo, hi)
        };
        decided.unwrap_or_else(|| inside(self.other_at(axis, value)))
    }

    /// Whether the piece may meet the box `[lo, hi]`: its control points' box (which holds
    /// the curve) is tested, halving the curve `depth` times where it overlaps.
    pub fn meets_rect(&self, lo: DVec2, hi: DVec2, depth: u32) -> bool {
        match &self.exact {
            None => cubic_meets_rect(&self.p, lo, hi, depth),
            Some(h) => rational_meets_rect(h, lo, hi, depth),
        }
    }
}

/// The cubic with coefficients `k` at `t`.
#[inline(always)]
fn bern3(k: &[f64; 4], t: f64) -> f64 {
    let s = 1.0 - t;
    k[0] * (s * s * s) + k[1] * (3.0 * s * s * t) + k[2] * (3.0 * s * t * t) + k[3] * (t * t * t)
}

/// `c(t) - value` and its derivative for the cubic with coefficients `c`.
#[inline(always)]
fn cubic_axis(c: &[f64; 4], value: f64, t: f64) -> (f64, f64) {
    let s = 1.0 - t;
    let d = 3.0 * ((c[1] - c[0]) * s * s + 2.0 * (c[2] - c[1]) * s * t + (c[3] - c[2]) * t * t);
    (bern3(c, t) - value, d)
}

/// `C(t) - value W(t)` and its derivative for the homogeneous curve `h`: zero where the
/// curve's coordinate `axis` is `value`, with the sign of `c(t) - value` (`W > 0`).
#[inline]
fn rational_axis(h: &[DVec3], axis: usize, value: f64, t: f64) -> (f64, f64) {
    let (q, d) = de_casteljau(h, t);
    (q[axis] - value * q.z, d[axis] - value * d.z)
}

/// Bracketed Newton on the monotone crossing `f` (value and derivative): `Some` as soon as the
/// bracket's image under `other` lies on one side of `[lo, hi)`, `None` where it cannot decide.
fn bracket_crossing(
    f: impl Fn(f64) -> (f64, f64),
    other: impl Fn(f64) -> f64,
    increasing: bool,
    mut t: f64,
    ends: (f64, f64),
    lo: f64,
    hi: f64,
) -> Option<bool> {
    let (mut a, mut b) = (0.0f64, 1.0f64);
    let (mut oa, mut ob) = ends;
    for _ in 0..48 {
        let (omin, omax) = if oa <= ob { (oa, ob) } else { (ob, oa) };
        if omin >= lo && omax < hi {
            return Some(true);
        }
        if omax < lo || omin >= hi {
            return Some(false);
        }
        if b - a <= 1e-12 {
            break;
        }
        let (v, d) = f(t);
        let ot = other(t);
        if (v < 0.0) == increasing {
            a = t;
            oa = ot;
        } else {
            b = t;
            ob = ot;
        }
        let mut n = if d != 0.0 { t - v / d } else { f64::NAN };
        if !(n > a && n < b) {
            n = 0.5 * (a + b);
        }
        t = n;
    }
    None
}

/// The `t` in `[0, 1]` where the monotone cubic with coefficients `c` equals `x`.
#[inline]
pub fn solve_monotone(c: [f64; 4], x: f64) -> f64 {
    let span = c[3] - c[0];
    if span == 0.0 {
        return 0.5;
    }
    solve_bracketed(|t| cubic_axis(&c, x, t), span > 0.0, ((x - c[0]) / span).clamp(0.0, 1.0))
}

/// The root in `[0, 1]` of `f` (value and derivative; one sign change, rising when
/// `increasing`) from `t`: Newton iteration kept inside a shrinking bracket, bisection where
/// Newton would leave it.
#[inline]
fn solve_bracketed(f: impl Fn(f64) -> (f64, f64), increasing: bool, mut t: f64) -> f64 {
    let (mut a, mut b) = (0.0f64, 1.0f64);
    for _ in 0..64 {
        let (v, d) = f(t);
        if v == 0.0 {
            return t;
        }
        if (v < 0.0) == increasing {
            a = t;
        } else {
            b = t;
        }
        let mut n = if d != 0.0 { t - v / d } else { f64::NAN };
        if !(n > a && n < b) {
            n = 0.5 * (a + b);
        }
        // 1e-15 in t: a few ulps, far below the on-curve tolerance.
        if (n - t).abs() <= 1e-15 || b - a <= 1e-15 {
            return n;
        }
        t = n;
    }
    t
}

fn cubic_meets_rect(p: &[DVec2; 4], lo: DVec2, hi: DVec2, depth: u32) -> bool {
    let (a, b) = p.iter().fold((p[0], p[0]), |(a, b), q| (a.min(*q), b.max(*q)));
    if a.x > hi.x || a.y > hi.y || b.x < lo.x || b.y < lo.y {
        return false;
    }
    let inside = |q: DVec2| q.x >= lo.x && q.y >= lo.y && q.x <= hi.x && q.y <= hi.y;
    if depth == 0 || inside(p[0]) || inside(p[3]) {
        return true;
    }
    cubic_meets_rect(&restrict(p, 0.0, 0.5), lo, hi, depth - 1)
        || cubic_meets_rect(&restrict(p, 0.5, 1.0), lo, hi, depth - 1)
}

fn rational_meets_rect(h: &[DVec3], lo: DVec2, hi: DVec2, depth: u32) -> bool {
    let q: Vec<DVec2> = h.iter().map(|h| h.truncate() / h.z).collect();
    let (a, b) = q.iter().fold((q[0], q[0]), |(a, b), p| (a.min(*p), b.max(*p)));
    if a.x > hi.x || a.y > hi.y || b.x < lo.x || b.y < lo.y {
        return false;
    }
    let inside = |p: DVec2| p.x >= lo.x && p.y >= lo.y && p.x <= hi.x && p.y <= hi.y;
    if depth == 0 || inside(q[0]) || inside(q[q.len() - 1]) {
        return true;
    }
    let (l, r) = split_homogeneous(h, 0.5);
    rational_meets_rect(&l, lo, hi, depth - 1) || rational_meets_rect(&r, lo, hi, depth - 1)
}

/// Roots in `(0, 1)` of `C' W - C W'` for coordinate `axis` of the homogeneous curve `h`:
/// where the rational curve's coordinate has an extremum.
fn rational_extrema(h: &[DVec3], axis: usize, out: &mut Vec<f64>) {
    let n = h.len() - 1;
    let b = binomials();
    // (C' W - C W') / n, degree 2n - 1: products of the degree n - 1 hodograph and the curve.
    let m = 2 * n - 1;
    let mut d = vec![0.0; m + 1];
    for i in 0..n {
        let (dc, dw) = (h[i + 1][axis] - h[i][axis], h[i + 1].z - h[i].z);
        for j in 0..=n {
            d[i + j] += b[n - 1][i] * b[n][j] * (dc * h[j].z - dw * h[j][axis]);
        }
    }
    for (k, x) in d.iter_mut().enumerate() {
        *x /= b[m][k];
    }
    bernstein_roots(&d, 0.0, 1.0, 0, out);
}

/// Isolates the roots in `(t0, t1)` of the Bernstein polynomial with coefficients `c` (over
/// that interval) by subdivision: no sign change among the coefficients, no root; one, one
/// root, found by bisection.
fn bernstein_roots(c: &[f64], t0: f64, t1: f64, depth: u32, out: &mut Vec<f64>) {
    let scale = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0) {
        return; // identically zero (a straight stretch): no isolated extremum
    }
    let eps = 1e-13 * scale;
    let signs: Vec<bool> = c.iter().filter(|x| x.abs() > eps).map(|x| *x > 0.0).collect();
    let changes = signs.windows(2).filter(|w| w[0] != w[1]).count();
    if changes == 0 {
        return;
    }
    let (first, last) = (c[0], c[c.len() - 1]);
    let value = |t: f64| {
        let mut w = c.to_vec();
        for k in 1..w.len() {
            for i in 0..w.len() - k {
                w[i] += (w[i + 1] - w[i]) * t;
            }
        }
        w[0]
    };
    if changes == 1 && first.abs() > eps && last.abs() > eps {
        let (mut a, mut b) = (0.0f64, 1.0f64);
        let rising = last > 0.0;
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if (value(m) < 0.0) == rising {
                a = m;
            } else {
                b = m;
            }
        }
        push_root(t0 + (t1 - t0) * 0.5 * (a + b), out);
        return;
    }
    if depth >= 40 || t1 - t0 < 1e-12 {
        push_root(0.5 * (t0 + t1), out);
        return;
    }
    // Halve (de Casteljau at 1/2 on the coefficients).
    let n = c.len();
    let (mut left, mut right) = (Vec::with_capacity(n), vec![0.0; n]);
    let mut work = c.to_vec();
    for k in 0..n {
        left.push(work[0]);
        right[n - 1 - k] = work[n - 1 - k];
        for i in 0..n - 1 - k {
            work[i] = 0.5 * (work[i] + work[i + 1]);
        }
    }
    let tm = 0.5 * (t0 + t1);
    bernstein_roots(&left, t0, tm, depth + 1, out);
    bernstein_roots(&right, tm, t1, depth + 1, out);
}

fn push_root(t: f64, out: &mut Vec<f64>) {
    if t > 1e-12 && t < 1.0 - 1e-12 {
        out.push(t);
    }
}

/// Appends the monotone pieces of `seg` to `out`; zero-length pieces are dropped.
pub fn split_monotone(seg: &TrimSegment, out: &mut Vec<Piece>) {
    if seg.degree() <= 1 {
        let (a, b) = (seg.p[0], seg.p[1]);
        if a != b {
            out.push(Piece::new([a, a.lerp(b, 1.0 / 3.0), a.lerp(b, 2.0 / 3.0), b], true));
        }
        return;
    }
    let Some(c) = seg.to_cubic() else {
        split_rational(seg, out);
        return;
    };
    let mut ts = Vec::with_capacity(6);
    extrema([c[0].x, c[1].x, c[2].x, c[3].x], &mut ts);
    extrema([c[0].y, c[1].y, c[2].y, c[3].y], &mut ts);
    ts.sort_by(f64::total_cmp);
    ts.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    let mut prev = 0.0;
    let mut start = c[0];
    for &t in ts.iter().chain(std::iter::once(&1.0)) {
        let mut q = restrict(&c, prev, t);
        // Pieces chain exactly: the split points are shared.
        q[0] = start;
        if t == 1.0 {
            q[3] = c[3];
        }
        prev = t;
        if q[0] == q[3] && q[1] == q[0] && q[2] == q[0] {
            continue;
        }
        start = q[3];
        push_thin(q, 2, out);
    }
}

/// The rational (or higher-degree) segment split at its `s` and `t` extrema.
fn split_rational(seg: &TrimSegment, out: &mut Vec<Piece>) {
    let h = seg.homogeneous();
    let mut ts = Vec::new();
    rational_extrema(&h, 0, &mut ts);
    rational_extrema(&h, 1, &mut ts);
    ts.sort_by(f64::total_cmp);
    ts.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    let (mut rest, mut prev) = (h, 0.0);
    let (first, last) = (seg.start(), seg.end());
    let mut start = first;
    for &t in ts.iter().chain(std::iter::once(&1.0)) {
        let (mut q, r) =
            if t < 1.0 { split_homogeneous(&rest, (t - prev) / (1.0 - prev)) } else { (rest.clone(), Vec::new()) };
        // Pieces chain exactly: the split points are shared.
        let k = q.len() - 1;
        q[0] = (start * q[0].z).extend(q[0].z);
        if t == 1.0 {
            q[k] = (last * q[k].z).extend(q[k].z);
        }
        rest = r;
        prev = t;
        let end = q[k].truncate() / q[k].z;
        if end == start && q.iter().all(|p| p.truncate() / p.z == start) {
            continue;
        }
        start = end;
        push_thin_rational(q, 2, out);
    }
}

/// [`push_thin`] for a rational piece.
fn push_thin_rational(h: Vec<DVec3>, depth: u32, out: &mut Vec<Piece>) {
    let q: Vec<DVec2> = h.iter().map(|h| h.truncate() / h.z).collect();
    if depth > 0 && fat_line_width(&q) > (q[q.len() - 1] - q[0]).length() / 16.0 {
        let (l, r) = split_homogeneous(&h, 0.5);
        push_thin_rational(l, depth - 1, out);
        push_thin_rational(r, depth - 1, out);
        return;
    }
    out.push(Piece::rational(h));
}

/// The width of the band about the chord of the control polygon `q` that holds it.
fn fat_line_width(q: &[DVec2]) -> f64 {
    let (a, b) = (q[0], q[q.len() - 1]);
    let c = b - a;
    let len = c.length();
    let n = if len > 0.0 { c.perp() / len } else { DVec2::ZERO };
    let (lo, hi) = q.iter().fold((0.0f64, 0.0f64), |(lo, hi), p| {
        let d = n.dot(*p - a);
        (lo.min(d), hi.max(d))
    });
    hi - lo
}

/// Pushes the monotone cubic `q`, halved (up to `depth` times) until its fat line is thinner
/// than 1/16 of its chord, so that the fat-line test decides nearly every crossing.
fn push_thin(q: [DVec2; 4], depth: u32, out: &mut Vec<Piece>) {
    if depth > 0 && fat_line_width(&q) > (q[3] - q[0]).length() / 16.0 {
        let mut l = restrict(&q, 0.0, 0.5);
        let mut r = restrict(&q, 0.5, 1.0);
        l[0] = q[0];
        r[0] = l[3];
        r[3] = q[3];
        push_thin(l, depth - 1, out);
        push_thin(r, depth - 1, out);
        return;
    }
    let mut piece = Piece::new(q, false);
    // Rounding may leave an inner control point a hair outside the endpoint box: keep
    // the piece monotone by clamping it in.
    for k in 1..3 {
        piece.p[k] = piece.p[k].clamp(piece.lo, piece.hi);
    }
    out.push(piece);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_arc_splits_and_solves_exactly() {
        let l = crate::trim::TrimLoop::circle_arcs(DVec2::new(0.5, 0.5), 0.25, 3);
        let mut pieces = Vec::new();
        for s in &l.segments {
            split_monotone(s, &mut pieces);
        }
        // 3 arcs of 120 degrees, each crossing one or two extrema: 4 quadrants in all + the
        // arc joints that fall inside quadrants.
        assert!(pieces.len() >= 4, "{}", pieces.len());
        for p in &pieces {
            for k in 0..=20 {
                let t = k as f64 / 20.0;
                let q = eval_cubic(&p.p, t);
                assert!(q.cmpge(p.lo - 1e-15).all() && q.cmple(p.hi + 1e-15).all());
                if p.hi.y > p.lo.y {
                    assert!((p.x_at_y(q.y) - q.x).abs() < 1e-12, "{} {}", p.x_at_y(q.y), q.x);
                    let (a, b) = p.x_bounds(q.y);
                    assert!(a <= q.x + 1e-15 && q.x <= b + 1e-15, "{a} {} {b}", q.x);
                }
                if p.hi.x > p.lo.x {
                    let (a, b) = p.y_bounds(q.x);
                    assert!(a <= q.y + 1e-15 && q.y <= b + 1e-15, "{a} {} {b}", q.y);
                }
                if p.hi.x > p.lo.x {
                    assert!((p.y_at_x(q.x) - q.y).abs() < 1e-12);
                }
            }
        }
        // Chained: each piece starts where the previous ended.
        for w in pieces.windows(2) {
            assert_eq!(w[0].p[3], w[1].p[0]);
        }
    }

    #[test]
    fn zero_length_and_degenerate_segments_make_no_pieces() {
        let a = DVec2::new(0.3, 0.3);
        let mut pieces = Vec::new();
        split_monotone(&TrimSegment::line(a, a), &mut pieces);
        split_monotone(&TrimSegment::cubic(a, a, a, a), &mut pieces);
        assert!(pieces.is_empty());
    }
}
