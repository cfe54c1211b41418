//! Trim curves given only in model space (a 142 without a parameter-space curve): the model
//! curve (126, 110, 100 or a 102 of them) is projected onto its surface by point inversion
//! (a grid search for the start, then Gauss-Newton on `|S(s, t) - C(x)|^2`), and the
//! projected curve is fitted with cubic segments within the parameter-space tolerance.

use glam::{DAffine3, DVec2, DVec3};
use renderer::trim::TrimSegment;

use super::convert::fit_curve;
use super::model::Model;
use super::nurbs::NurbsCurve;
use super::params::{EntityError, R};
use super::surface::Surface;

/// One model-space curve piece: its point at a parameter, over a span.
pub struct ModelPiece {
    pub eval: Box<dyn Fn(f64) -> DVec3>,
    pub span: [f64; 2],
}

/// The model-space curve `ptr` as pieces in order (a 102 flattened), each with its 124.
pub fn model_curve_pieces(model: &Model, ptr: i64, line: usize, depth: usize, out: &mut Vec<ModelPiece>) -> R<()> {
    if depth > 16 {
        return Err(EntityError::new(line, "composite curves nested deeper than 16 (cyclic?)"));
    }
    let e = model.entry(ptr, line)?;
    let p = model.params(e)?;
    let xf = model.transform(e)?;
    match e.etype {
        126 => {
            let c = NurbsCurve::from_params(&p)?;
            let span = c.domain();
            out.push(ModelPiece { eval: Box::new(move |x| xf.transform_point3(c.eval3(x))), span });
        }
        110 => {
            let (a, b) =
                (DVec3::new(p.real(1)?, p.real(2)?, p.real(3)?), DVec3::new(p.real(4)?, p.real(5)?, p.real(6)?));
            out.push(ModelPiece { eval: Box::new(move |x| xf.transform_point3(a + (b - a) * x)), span: [0.0, 1.0] });
        }
        100 => {
            let z = p.real(1)?;
            let c = DVec2::new(p.real(2)?, p.real(3)?);
            let (a, b) = (DVec2::new(p.real(4)?, p.real(5)?) - c, DVec2::new(p.real(6)?, p.real(7)?) - c);
            let (r, a0) = (a.length(), a.to_angle());
            let mut a1 = b.to_angle();
            while a1 <= a0 + 1e-12 {
                a1 += std::f64::consts::TAU;
            }
            let f = move |t: f64| xf.transform_point3((c + DVec2::from_angle(t) * r).extend(z));
            out.push(ModelPiece { eval: Box::new(f), span: [a0, a1] });
        }
        102 => {
            for k in 0..p.count(1, 1 << 20)? {
                model_curve_pieces(model, p.int(2 + k)?, p.line(2 + k), depth + 1, out)?;
            }
        }
        t => {
            let msg = format!("model-space curve D {} is entity type {t}, which cannot be projected yet", e.de);
            return Err(EntityError::new(e.line, msg));
        }
    }
    Ok(())
}

/// Points along a model-space curve (33 per piece), for the extent of a plane.
pub fn model_curve_points(model: &Model, ptr: i64, line: usize) -> R<Vec<DVec3>> {
    let mut pieces = Vec::new();
    model_curve_pieces(model, ptr, line, 0, &mut pieces)?;
    Ok(pieces
        .iter()
        .flat_map(|p| (0..=32).map(move |k| (p.eval)(p.span[0] + (p.span[1] - p.span[0]) * k as f64 / 32.0)))
        .collect())
}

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
