//! Trimmed surfaces: closed loops of 2D Bézier segments in a surface's `(s, t)` parameter
//! domain, shared by all the Bézier patches the surface was converted into.
//!
//! - [`TrimSegment`], [`TrimLoop`], [`TrimSurface`]: the data, as an importer fills it. A point
//!   is kept when it lies inside an odd number of loops (the even-odd rule), so outer loops,
//!   holes and islands nest to any depth and the file's loop orientation does not matter.
//! - [`PatchTrim`]: which surface a patch belongs to and the `(s, t)` rectangle its `(u, v)`
//!   square maps onto (an affine map, as knot insertion produces).
//! - [`grid::TrimGrid`]: the per-surface 2D acceleration structure that classifies a hit's
//!   parameter point exactly against the curves (monotone pieces, crossings by root finding).
//! - [`prepared::PreparedTrims`]: a scene's grids and per-patch maps, and the culling and
//!   bound-shrinking preprocess.
//! - [`repair`]: real-file cleanup (gaps, zero-length segments) with warnings.
//! - [`reference`]: the brute-force winding-number reference the tests and bench compare with.

pub mod grid;
pub mod piece;
pub mod prepared;
pub mod reference;
pub mod repair;

use glam::{DVec2, DVec3};

use crate::geometry::bezier_patch::Lerp;
pub use crate::geometry::rational_patch::MAX_DEGREE;

/// A rational Bézier curve segment of degree 1 to [`MAX_DEGREE`] in the `(s, t)` domain: the
/// file's own curve (an IGES 126 piece, a circle as the rational quadratic it is).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "crate::codec::SegmentNet")]
pub struct TrimSegment {
    /// Control points, `degree + 1` of them.
    pub p: Vec<DVec2>,
    /// A positive weight per control point; empty for a polynomial segment.
    pub w: Vec<f64>,
}

impl TrimSegment {
    pub fn line(a: DVec2, b: DVec2) -> Self {
        Self { p: vec![a, b], w: Vec::new() }
    }

    pub fn quadratic(a: DVec2, b: DVec2, c: DVec2) -> Self {
        Self { p: vec![a, b, c], w: Vec::new() }
    }

    pub fn cubic(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> Self {
        Self { p: vec![a, b, c, d], w: Vec::new() }
    }

    /// A polynomial segment through 2 to `MAX_DEGREE + 1` control points; `None` otherwise.
    pub fn from_points(pts: &[DVec2]) -> Option<Self> {
        (2..=MAX_DEGREE + 1).contains(&pts.len()).then(|| Self { p: pts.to_vec(), w: Vec::new() })
    }

    /// A rational segment; `None` for a bad count or a weight that is not positive and finite.
    /// Equal weights make it polynomial.
    pub fn rational(pts: &[DVec2], weights: &[f64]) -> Option<Self> {
        let ok = weights.len() == pts.len() && weights.iter().all(|w| *w > 0.0 && w.is_finite());
        let mut s = Self::from_points(pts).filter(|_| ok)?;
        if weights.iter().any(|w| *w != weights[0]) {
            s.w = weights.to_vec();
        }
        Some(s)
    }

    /// A circular arc of at most 180 degrees from angle `a0` to `a1` about `c`: the exact
    /// rational quadratic (middle weight `cos(half angle)`).
    pub fn arc(c: DVec2, r: f64, a0: f64, a1: f64) -> Self {
        let h = 0.5 * (a1 - a0);
        let (d0, d1, dm) = (DVec2::from_angle(a0), DVec2::from_angle(a1), DVec2::from_angle(a0 + h));
        let pts = [c + d0 * r, c + dm * (r / h.cos()), c + d1 * r];
        Self::rational(&pts, &[1.0, h.cos(), 1.0]).unwrap_or_else(|| Self::line(pts[0], pts[2]))
    }

    pub fn degree(&self) -> usize {
        self.p.len().saturating_sub(1)
    }

    pub fn is_rational(&self) -> bool {
        !self.w.is_empty()
    }

    pub fn points(&self) -> &[DVec2] {
        &self.p
    }

    pub fn start(&self) -> DVec2 {
        self.p[0]
    }

    pub fn end(&self) -> DVec2 {
        self.p[self.p.len() - 1]
    }

    /// Homogeneous control points `(w x, w y, w)`.
    pub fn homogeneous(&self) -> Vec<DVec3> {
        let w = |i: usize| self.w.get(i).copied().unwrap_or(1.0);
        self.p.iter().enumerate().map(|(i, q)| (*q * w(i)).extend(w(i))).collect()
    }

    /// The same curve as a cubic, for polynomial segments of degree 1 to 3 (degree elevation
    /// is exact).
    pub fn to_cubic(&self) -> Option<[DVec2; 4]> {
        let p = &self.p;
        if self.is_rational() {
            return None;
        }
        match p.len() {
            2 => Some([p[0], p[0].lerp(p[1], 1.0 / 3.0), p[0].lerp(p[1], 2.0 / 3.0), p[1]]),
            3 => Some([p[0], p[0] + (p[1] - p[0]) * (2.0 / 3.0), p[2] + (p[1] - p[2]) * (2.0 / 3.0), p[2]]),
            4 => Some([p[0], p[1], p[2], p[3]]),
            _ => None,
        }
    }

    pub fn eval(&self, t: f64) -> DVec2 {
        match self.to_cubic() {
            Some(c) => eval_cubic(&c, t),
            None => {
                let h = de_casteljau(&self.homogeneous(), t).0;
                h.truncate() / h.z
            }
        }
    }

    /// The segment run backwards.
    pub fn reversed(&self) -> Self {
        let (mut p, mut w) = (self.p.clone(), self.w.clone());
        p.reverse();
        w.reverse();
        Self { p, w }
    }

    pub fn is_finite(&self) -> bool {
        self.p.iter().all(|p| p.is_finite()) && self.w.iter().all(|w| *w > 0.0 && w.is_finite())
    }
}

/// The homogeneous Bézier curve `h` at `t` and its derivative (de Casteljau).
pub fn de_casteljau(h: &[DVec3], t: f64) -> (DVec3, DVec3) {
    let n = h.len() - 1;
    if n == 0 {
        return (h[0], DVec3::ZERO);
    }
    let (mut buf, mut heap) = ([DVec3::ZERO; MAX_DEGREE + 1], Vec::new());
    let b: &mut [DVec3] = if n <= MAX_DEGREE {
        buf[..=n].copy_from_slice(h);
        &mut buf[..=n]
    } else {
        heap.extend_from_slice(h);
        &mut heap
    };
    for k in 1..n {
        for i in 0..=n - k {
            b[i] = b[i].lerp(b[i + 1], t);
        }
    }
    (b[0].lerp(b[1], t), (b[1] - b[0]) * n as f64)
}

/// The Bézier curve `h` (of any point type; homogeneous for a rational curve) split at `t`
/// into its parts over `[0, t]` and `[t, 1]` (de Casteljau).
pub fn split_homogeneous<P: Lerp>(h: &[P], t: f64) -> (Vec<P>, Vec<P>) {
    let (mut left, mut right) = (h.to_vec(), h.to_vec());
    split_into(h, t, &mut left, &mut right);
    (left, right)
}

/// [`split_homogeneous`] into `left` and `right` (each as long as `h`), without allocating.
#[inline]
pub fn split_into<P: Lerp>(h: &[P], t: f64, left: &mut [P], right: &mut [P]) {
    let n = h.len();
    right.copy_from_slice(h);
    for (k, l) in left.iter_mut().enumerate() {
        *l = right[0];
        for i in 0..n - 1 - k {
            right[i] = right[i].lerp_to(right[i + 1], t);
        }
    }
    // Each `right[i]` was last written at level `n - 1 - i`, as its last point: the right half.
}

/// A cubic Bézier curve at `t`.
#[inline(always)]
pub fn eval_cubic(p: &[DVec2; 4], t: f64) -> DVec2 {
    let s = 1.0 - t;
    p[0] * (s * s * s) + p[1] * (3.0 * s * s * t) + p[2] * (3.0 * s * t * t) + p[3] * (t * t * t)
}

/// A closed loop: each segment should start where the previous one ends (gaps are closed by
/// [`repair`], with a warning).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrimLoop {
    pub segments: Vec<TrimSegment>,
}

/// `0.5522847498`: the cubic Bézier quarter-circle handle length, radial error 2.7e-4 r.
pub const KAPPA: f64 = 0.552_284_749_830_793_4;

impl TrimLoop {
    /// A closed polygon through `pts`.
    pub fn polygon(pts: &[DVec2]) -> Self {
        let n = pts.len();
        Self { segments: (0..n).map(|i| TrimSegment::line(pts[i], pts[(i + 1) % n])).collect() }
    }

    /// The axis-aligned rectangle `[lo, hi]`, counter-clockwise.
    pub fn rect(lo: DVec2, hi: DVec2) -> Self {
        Self::polygon(&[lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)])
    }

    /// A circle of four cubic arcs, counter-clockwise.
    pub fn circle(c: DVec2, r: f64) -> Self {
        Self::circle_arcs(c, r, 4)
    }

    /// A circle of `n >= 1` cubic arcs (handle length from the arc angle), counter-clockwise.
    pub fn circle_arcs(c: DVec2, r: f64, n: usize) -> Self {
        let n = n.max(1);
        let da = std::f64::consts::TAU / n as f64;
        let k = 4.0 / 3.0 * (da / 4.0).tan();
        let segments = (0..n)
            .map(|i| {
                let (a0, a1) = (da * i as f64, da * (i + 1) as f64);
                let (d0, d1) = (DVec2::from_angle(a0), DVec2::from_angle(a1));
                let (p0, p3) = (c + d0 * r, c + d1 * r);
                TrimSegment::cubic(p0, p0 + d0.perp() * (k * r), p3 - d1.perp() * (k * r), p3)
            })
            .collect();
        Self { segments }
    }

    /// The same loop run backwards.
    pub fn reversed(&self) -> Self {
        let segments = self.segments.iter().rev().map(TrimSegment::reversed).collect();
        Self { segments }
    }
}

/// The trim loops of one surface. A point is kept when it lies inside an odd number of them.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrimSurface {
    pub loops: Vec<TrimLoop>,
}

impl TrimSurface {
    pub fn segment_count(&self) -> usize {
        self.loops.iter().map(|l| l.segments.len()).sum()
    }
}

/// Patch `patch` belongs to trimmed surface `surface`; its `(u, v)` in `[0, 1]^2` maps to
/// `(s, t) = (s[0] + u (s[1] - s[0]), t[0] + v (t[1] - t[0]))`, except that a direction marked
/// `angular` (`[s, t]`) is the angle that an exact rational quadratic arc over its range
/// reaches ([`arc_angle`]): a surface of revolution, a sphere's or torus's meridian, an
/// extruded circle, traced exactly and trimmed in its file's angles.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PatchTrim {
    pub patch: u32,
    pub surface: u32,
    pub s: [f64; 2],
    pub t: [f64; 2],
    pub angular: [bool; 2],
}

impl PatchTrim {
    #[inline(always)]
    pub fn map(&self, u: f64, v: f64) -> DVec2 {
        DVec2::new(along(self.s, self.angular[0], u), along(self.t, self.angular[1], v))
    }

    /// The `(u, v)` of a point of the surface's domain (the inverse of [`PatchTrim::map`]).
    pub fn unmap(&self, st: DVec2) -> DVec2 {
        DVec2::new(back(self.s, self.angular[0], st.x), back(self.t, self.angular[1], st.y))
    }
}

/// The point at `x` in `[0, 1]` of the range `r`: linear, or `angular`, the angle of the
/// exact arc over it ([`arc_angle`]).
#[inline(always)]
pub fn along(r: [f64; 2], angular: bool, x: f64) -> f64 {
    if angular { arc_angle(r[0], r[1] - r[0], x) } else { r[0] + x * (r[1] - r[0]) }
}

/// The inverse of [`along`].
#[inline]
pub fn back(r: [f64; 2], angular: bool, y: f64) -> f64 {
    if angular { arc_param(r[0], r[1] - r[0], y) } else { (y - r[0]) / (r[1] - r[0]) }
}

/// The angle at parameter `v` of the rational quadratic arc (middle weight `cos(dt / 2)`) from
/// angle `t0` to `t0 + dt`: `tan((angle - middle) / 2) = (2 v - 1) tan(dt / 4)`.
#[inline]
pub fn arc_angle(t0: f64, dt: f64, v: f64) -> f64 {
    t0 + 0.5 * dt + 2.0 * ((2.0 * v - 1.0) * (0.25 * dt).tan()).atan()
}

/// The inverse of [`arc_angle`].
#[inline]
pub fn arc_param(t0: f64, dt: f64, angle: f64) -> f64 {
    0.5 * ((0.5 * (angle - t0 - 0.5 * dt)).tan() / (0.25 * dt).tan() + 1.0)
}

/// What trimming made of a hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrimState {
    /// The patch has no trim.
    Untrimmed,
    /// Inside the trim (or on a curve): the hit counts.
    Kept,
    /// Outside the trim: the hit is cut away.
    Trimmed,
}

impl TrimState {
    pub fn label(self) -> &'static str {
        match self {
            TrimState::Untrimmed => "untrimmed",
            TrimState::Kept => "kept",
            TrimState::Trimmed => "trimmed",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angular_directions_follow_the_exact_arc_and_invert() {
        // The rational quadratic arcs over each range (as the patches are built): the angle
        // the map gives at u (v) is the angle of the arc's point there, in either direction.
        let (sa, ta) = (TrimSegment::arc(DVec2::ZERO, 1.0, 0.2, 1.5), TrimSegment::arc(DVec2::ZERO, 1.0, -0.4, 0.9));
        let pt = PatchTrim { patch: 0, surface: 0, s: [0.2, 1.5], t: [-0.4, 0.9], angular: [true, true] };
        let prepared = prepared::PreparedTrims::build(&[TrimSurface::default()], &[pt], 1, &Default::default());
        let m = prepared.patch(0).expect("trimmed");
        for k in 0..=16 {
            let x = k as f64 / 16.0;
            let (p, q) = (sa.eval(x), ta.eval(1.0 - x));
            let st = pt.map(x, 1.0 - x);
            assert!((st.x - p.y.atan2(p.x)).abs() < 1e-14 && (st.y - q.y.atan2(q.x)).abs() < 1e-14, "{x}: {st}");
            assert!((pt.unmap(st) - DVec2::new(x, 1.0 - x)).length() < 1e-13);
            assert_eq!(m.st(x, 1.0 - x), st);
        }
        // One direction only: the other is linear.
        let pt = PatchTrim { angular: [false, true], ..pt };
        assert!((pt.map(0.25, 0.0).x - (0.2 + 0.25 * 1.3)).abs() < 1e-15);
    }
}
