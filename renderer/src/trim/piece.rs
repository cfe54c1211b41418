//! Monotone pieces: trim segments split at their `s` and `t` extrema, so each piece crosses
//! any horizontal or vertical line at most once and its bounding box is the box of its two
//! endpoints. Crossings are found by safeguarded Newton iteration on the exact cubic (as in
//! Nishita et al. 1990 and Martin et al. 2000 for trim curves), not on a polyline.

use glam::DVec2;

use crate::trim::{TrimSegment, eval_cubic};

/// A piece monotone in both coordinates, as a cubic (lines keep `line = true` and are solved
/// in closed form).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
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
        let mut piece = Self { lo: p[0].min(p[3]), hi: p[0].max(p[3]), p, line, fx: [0.0; 3], fy: [0.0; 3] };
        piece.fit_fat_lines();
        piece
    }

    /// The chord and the band around it that holds the control polygon (hence the curve).
    fn fit_fat_lines(&mut self) {
        let p = self.p;
        let c = p[3] - p[0];
        let len = c.length();
        let slack = 1e-12 * (len + p[0].abs().max_element() + p[3].abs().max_element());
        let (mut d0, mut d1) = (0.0f64, 0.0f64);
        if len > 0.0 && !self.line {
            let n = c.perp() / len;
            for q in &p[1..3] {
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
        let p = &self.p;
        if self.line {
            let dy = p[3].y - p[0].y;
            if dy == 0.0 {
                return p[0].x;
            }
            let t = ((y - p[0].y) / dy).clamp(0.0, 1.0);
            return p[0].x + (p[3].x - p[0].x) * t;
        }
        let t = solve_monotone([p[0].y, p[1].y, p[2].y, p[3].y], y);
        eval_cubic(p, t).x
    }

    /// Where the piece crosses the vertical line at `x`, for `x` in `[lo.x, hi.x]`.
    #[inline]
    pub fn y_at_x(&self, x: f64) -> f64 {
        let p = &self.p;
        if self.line {
            let dx = p[3].x - p[0].x;
            if dx == 0.0 {
                return p[0].y;
            }
            let t = ((x - p[0].x) / dx).clamp(0.0, 1.0);
            return p[0].y + (p[3].y - p[0].y) * t;
        }
        let t = solve_monotone([p[0].x, p[1].x, p[2].x, p[3].x], x);
        eval_cubic(p, t).y
    }
}

impl Piece {
    /// Whether the piece's crossing of `axis = value` (0: the vertical line `x = value`, 1:
    /// the horizontal line `y = value`; `value` in the piece's range) has its other
    /// coordinate in `[lo, hi)`. Bracketed Newton that stops as soon as the bracket's image
    /// lies on one side of the interval; where it cannot (the crossing within a few ulps of
    /// `lo` or `hi`), the full solve decides, as the cell-centre states were computed.
    #[inline]
    pub fn crossing_in(&self, axis: usize, value: f64, lo: f64, hi: f64) -> bool {
        let p = &self.p;
        let c = [p[0][axis], p[1][axis], p[2][axis], p[3][axis]];
        let o = [p[0][1 - axis], p[1][1 - axis], p[2][1 - axis], p[3][1 - axis]];
        let inside = |x: f64| x >= lo && x < hi;
        if self.line {
            let d = c[3] - c[0];
            let t = if d == 0.0 { 0.5 } else { ((value - c[0]) / d).clamp(0.0, 1.0) };
            return inside(o[0] + (o[3] - o[0]) * t);
        }
        let bern = |k: &[f64; 4], t: f64| {
            let s = 1.0 - t;
            k[0] * (s * s * s) + k[1] * (3.0 * s * s * t) + k[2] * (3.0 * s * t * t) + k[3] * (t * t * t)
        };
        let increasing = c[3] >= c[0];
        let (mut a, mut b) = (0.0f64, 1.0f64);
        let (mut oa, mut ob) = (o[0], o[3]);
        let span = c[3] - c[0];
        let mut t = if span != 0.0 { ((value - c[0]) / span).clamp(0.0, 1.0) } else { 0.5 };
        for _ in 0..48 {
            let (omin, omax) = if oa <= ob { (oa, ob) } else { (ob, oa) };
            if omin >= lo && omax < hi {
                return true;
            }
            if omax < lo || omin >= hi {
                return false;
            }
            if b - a <= 1e-12 {
                break;
            }
            let v = bern(&c, t) - value;
            let ot = bern(&o, t);
            if (v < 0.0) == increasing {
                a = t;
                oa = ot;
            } else {
                b = t;
                ob = ot;
            }
            let s = 1.0 - t;
            let d = 3.0 * ((c[1] - c[0]) * s * s + 2.0 * (c[2] - c[1]) * s * t + (c[3] - c[2]) * t * t);
            let mut n = if d != 0.0 { t - v / d } else { f64::NAN };
            if !(n > a && n < b) {
                n = 0.5 * (a + b);
            }
            t = n;
        }
        let x = if axis == 0 { self.y_at_x(value) } else { self.x_at_y(value) };
        inside(x)
    }
}

/// The `t` in `[0, 1]` where the monotone cubic with coefficients `c` equals `x`: Newton
/// iteration kept inside a shrinking bracket, bisection where Newton would leave it.
#[inline]
pub fn solve_monotone(c: [f64; 4], x: f64) -> f64 {
    let f = |t: f64| {
        let s = 1.0 - t;
        c[0] * (s * s * s) + c[1] * (3.0 * s * s * t) + c[2] * (3.0 * s * t * t) + c[3] * (t * t * t) - x
    };
    let df = |t: f64| {
        let s = 1.0 - t;
        3.0 * ((c[1] - c[0]) * s * s + 2.0 * (c[2] - c[1]) * s * t + (c[3] - c[2]) * t * t)
    };
    let increasing = c[3] >= c[0];
    let (mut a, mut b) = (0.0f64, 1.0f64);
    let span = c[3] - c[0];
    if span == 0.0 {
        return 0.5;
    }
    // Start from the chord.
    let mut t = ((x - c[0]) / span).clamp(0.0, 1.0);
    for _ in 0..64 {
        let v = f(t);
        if v == 0.0 {
            return t;
        }
        if (v < 0.0) == increasing {
            a = t;
        } else {
            b = t;
        }
        let d = df(t);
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

/// Appends the monotone pieces of `seg` to `out`; zero-length pieces are dropped.
pub fn split_monotone(seg: &TrimSegment, out: &mut Vec<Piece>) {
    if seg.degree <= 1 {
        let (a, b) = (seg.p[0], seg.p[1]);
        if a != b {
            out.push(Piece::new([a, a.lerp(b, 1.0 / 3.0), a.lerp(b, 2.0 / 3.0), b], true));
        }
        return;
    }
    let c = seg.to_cubic();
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

/// Pushes the monotone cubic `q`, halved (up to `depth` times) until its fat line is thinner
/// than 1/16 of its chord, so that the fat-line test decides nearly every crossing.
fn push_thin(q: [DVec2; 4], depth: u32, out: &mut Vec<Piece>) {
    let c = q[3] - q[0];
    let len = c.length();
    let n = if len > 0.0 { c.perp() / len } else { DVec2::ZERO };
    let (d1, d2) = (n.dot(q[1] - q[0]), n.dot(q[2] - q[0]));
    let width = d1.max(d2).max(0.0) - d1.min(d2).min(0.0);
    if depth > 0 && width > len / 16.0 {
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
