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

use glam::DVec2;

/// A Bézier curve segment of degree 1 to 3: control points `p[0..=degree]` (the rest unused).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrimSegment {
    pub degree: u8,
    pub p: [DVec2; 4],
}

impl TrimSegment {
    pub fn line(a: DVec2, b: DVec2) -> Self {
        Self { degree: 1, p: [a, b, b, b] }
    }

    pub fn quadratic(a: DVec2, b: DVec2, c: DVec2) -> Self {
        Self { degree: 2, p: [a, b, c, c] }
    }

    pub fn cubic(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> Self {
        Self { degree: 3, p: [a, b, c, d] }
    }

    /// A segment through 2 to 4 control points; `None` for any other count.
    pub fn from_points(pts: &[DVec2]) -> Option<Self> {
        match *pts {
            [a, b] => Some(Self::line(a, b)),
            [a, b, c] => Some(Self::quadratic(a, b, c)),
            [a, b, c, d] => Some(Self::cubic(a, b, c, d)),
            _ => None,
        }
    }

    pub fn points(&self) -> &[DVec2] {
        &self.p[..=self.degree.clamp(1, 3) as usize]
    }

    pub fn start(&self) -> DVec2 {
        self.p[0]
    }

    pub fn end(&self) -> DVec2 {
        self.p[self.degree.clamp(1, 3) as usize]
    }

    /// The same curve as a cubic (degree elevation is exact).
    pub fn to_cubic(&self) -> [DVec2; 4] {
        let p = &self.p;
        match self.degree {
            1 => [p[0], p[0].lerp(p[1], 1.0 / 3.0), p[0].lerp(p[1], 2.0 / 3.0), p[1]],
            2 => [p[0], p[0] + (p[1] - p[0]) * (2.0 / 3.0), p[2] + (p[1] - p[2]) * (2.0 / 3.0), p[2]],
            _ => *p,
        }
    }

    pub fn eval(&self, t: f64) -> DVec2 {
        eval_cubic(&self.to_cubic(), t)
    }

    pub fn is_finite(&self) -> bool {
        self.points().iter().all(|p| p.is_finite())
    }
}

/// A cubic Bézier curve at `t`.
#[inline(always)]
pub fn eval_cubic(p: &[DVec2; 4], t: f64) -> DVec2 {
    let s = 1.0 - t;
    p[0] * (s * s * s) + p[1] * (3.0 * s * s * t) + p[2] * (3.0 * s * t * t) + p[3] * (t * t * t)
}

/// A closed loop: each segment should start where the previous one ends (gaps are closed by
/// [`repair`], with a warning).
#[derive(Clone, Debug, Default, PartialEq)]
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
        let segments = self
            .segments
            .iter()
            .rev()
            .map(|s| {
                let mut pts: Vec<DVec2> = s.points().to_vec();
                pts.reverse();
                TrimSegment::from_points(&pts).unwrap_or(*s)
            })
            .collect();
        Self { segments }
    }
}

/// The trim loops of one surface. A point is kept when it lies inside an odd number of them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrimSurface {
    pub loops: Vec<TrimLoop>,
}

impl TrimSurface {
    pub fn segment_count(&self) -> usize {
        self.loops.iter().map(|l| l.segments.len()).sum()
    }
}

/// Patch `patch` belongs to trimmed surface `surface`; its `(u, v)` in `[0, 1]^2` maps to
/// `(s, t) = (s[0] + u (s[1] - s[0]), t[0] + v (t[1] - t[0]))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchTrim {
    pub patch: u32,
    pub surface: u32,
    pub s: [f64; 2],
    pub t: [f64; 2],
}

impl PatchTrim {
    #[inline(always)]
    pub fn map(&self, u: f64, v: f64) -> DVec2 {
        DVec2::new(self.s[0] + u * (self.s[1] - self.s[0]), self.t[0] + v * (self.t[1] - self.t[0]))
    }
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
