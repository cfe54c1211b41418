//! Trim curves given only in model space (a 142 without a parameter-space curve): the model
//! curve (126, 110, 100 or a 102 of them) is projected onto its surface by point inversion
//! (a grid search for the start, then Gauss-Newton on `|S(s, t) - C(x)|^2`), and the
//! projected curve is fitted with cubic segments within the parameter-space tolerance.

use glam::{DAffine3, DVec2, DVec3};
use renderer::trim::TrimSegment;

use super::convert::fit_curve;
use super::curve::ModelPiece;
use super::surface::Surface;

/// Point inversion on one surface (in the surface's own definition space).
pub struct Inverter<'a> {
    surface: &'a Surface,
    domain: [[f64; 2]; 2],
    grid: Vec<(DVec2, DVec3)>,
}

impl<'a> Inverter<'a> {
    pub fn new(surface: &'a Surface) -> Self {
        let domain = surface.domain();
        let n = 32;
        let mut grid = Vec::with_capacity((n + 1) * (n + 1));
        for j in 0..=n {
            for i in 0..=n {
                let q = DVec2::new(
                    domain[0][0] + (domain[0][1] - domain[0][0]) * i as f64 / n as f64,
                    domain[1][0] + (domain[1][1] - domain[1][0]) * j as f64 / n as f64,
                );
                grid.push((q, surface.eval(q.x, q.y)));
            }
        }
        Self { surface, domain, grid }
    }

    /// The grid point nearest to `p`.
    pub fn start(&self, p: DVec3) -> DVec2 {
        self.grid
            .iter()
            .min_by(|a, b| (a.1 - p).length_squared().total_cmp(&(b.1 - p).length_squared()))
            .map_or(DVec2::ZERO, |g| g.0)
    }

    /// The `(s, t)` whose surface point is nearest to `p`, from `start` (Gauss-Newton with
    /// central-difference derivatives, clamped to the domain).
    pub fn invert(&self, p: DVec3, start: DVec2) -> DVec2 {
        let [ds, dt] = self.domain;
        let h = DVec2::new((ds[1] - ds[0]) * 1e-6, (dt[1] - dt[0]) * 1e-6);
        let clamp = |q: DVec2| DVec2::new(q.x.clamp(ds[0], ds[1]), q.y.clamp(dt[0], dt[1]));
        let mut q = clamp(start);
        for _ in 0..24 {
            let s = self.surface.eval(q.x, q.y);
            let su = (self.surface.eval(q.x + h.x, q.y) - self.surface.eval(q.x - h.x, q.y)) / (2.0 * h.x);
            let sv = (self.surface.eval(q.x, q.y + h.y) - self.surface.eval(q.x, q.y - h.y)) / (2.0 * h.y);
            let r = p - s;
            let (a, b, c) = (su.dot(su), su.dot(sv), sv.dot(sv));
            let det = a * c - b * b;
            if !det.is_normal() {
                break;
            }
            let (gu, gv) = (su.dot(r), sv.dot(r));
            let step = DVec2::new((c * gu - b * gv) / det, (a * gv - b * gu) / det);
            let next = clamp(q + step);
            let moved = (next - q).abs();
            q = next;
            if moved.x <= h.x * 1e-3 && moved.y <= h.y * 1e-3 {
                break;
            }
        }
        q
    }
}

/// The model-space curve pieces projected onto `surface` (`to_surface` maps model space to
/// the surface's definition space) and fitted within `tol` in `(s, t)`; returns the segments
/// and the largest model-space distance from the surface point of a segment to the curve.
pub fn project_pieces(
    surface: &Surface,
    to_surface: DAffine3,
    pieces: &[ModelPiece],
    tol: f64,
) -> (Vec<TrimSegment>, f64) {
    let inv = Inverter::new(surface);
    let mut out = Vec::new();
    let mut dist: f64 = 0.0;
    let mut last: Option<DVec2> = None;
    for piece in pieces {
        let [a, b] = piece.span;
        // Dense warm-started samples give every later inversion a start next to its answer.
        let n = 64;
        let mut samples = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let x = a + (b - a) * k as f64 / n as f64;
            let p = to_surface.transform_point3((piece.eval)(x));
            let residual = |q: &DVec2| (surface.eval(q.x, q.y) - p).length_squared();
            let q = [last, Some(inv.start(p))]
                .into_iter()
                .flatten()
                .map(|start| inv.invert(p, start))
                .min_by(|x, y| residual(x).total_cmp(&residual(y)))
                .unwrap_or_default();
            samples.push(q);
            last = Some(q);
        }
        let f = |x: f64| {
            let k = (((x - a) / (b - a)) * n as f64).round().clamp(0.0, n as f64) as usize;
            inv.invert(to_surface.transform_point3((piece.eval)(x)), samples[k])
        };
        let mut segs = Vec::new();
        fit_curve(&f, [a, b], tol, 0, &mut segs);
        for (seg, [x0, x1]) in segs {
            for k in 0..=8 {
                let u = k as f64 / 8.0;
                let q = seg.eval(u);
                let want = to_surface.transform_point3((piece.eval)(x0 + (x1 - x0) * u));
                dist = dist.max((surface.eval(q.x, q.y) - want).length());
            }
            out.push(seg);
        }
    }
    (out, dist)
}
