//! Entity 144 (trimmed surface) with 142 (curve on a parametric surface): the boundary curves
//! in the surface's `(s, t)` domain, from 126 (B-spline), 110 (line), 100 (circular arc) and
//! 102 (composite) curves, as [`TrimLoop`]s of Bézier segments.

use glam::DVec2;
use renderer::trim::{TrimLoop, TrimSegment};

use super::convert::{curve_to_segments, fit_curve};
use super::curve::model_curve_pieces;
use super::model::{Entry, Model};
use super::nurbs::{CurvePiece, NurbsCurve};
use super::params::{EntityError, R};
use super::project::project_pieces;
use super::spline::SplineCurve;
use super::surface::Surface;
use glam::DAffine3;

/// A trimmed surface's loops, the number of curves converted and the warnings on the way.
#[derive(Debug, Default)]
pub struct Trims {
    pub loops: Vec<TrimLoop>,
    pub curves: usize,
    /// Max distance in `(s, t)` between the segments and the original 126 curves (sampled).
    pub max_error: f64,
    /// The outer loop is the surface's domain rectangle (none given, or it failed).
    pub domain_outer: bool,
    /// Curves projected from model space, and the largest model-space distance between
    /// the surface at a projected segment and its curve.
    pub projected: usize,
    pub max_projection_distance: f64,
    pub warnings: Vec<(usize, String)>,
}

/// The 144's loops. `domain` is the surface's `[[s0, s1], [t0, t1]]`, used as the outer loop
/// when the 144 has none (N1 = 0) or when its outer loop cannot be converted.
/// `surface` (with the map from model space to its definition space) lets loops given only as
/// model-space curves be projected onto it.
pub fn trim_loops(
    model: &Model,
    e: &Entry,
    domain: [[f64; 2]; 2],
    tol: f64,
    surface: Option<(&Surface, DAffine3)>,
) -> R<Trims> {
    let p = model.params(e)?;
    let n1 = p.int(2)?;
    let n2 = p.count(3, 1 << 20)?;
    let mut t = Trims::default();
    let rect = TrimLoop::rect(DVec2::new(domain[0][0], domain[1][0]), DVec2::new(domain[0][1], domain[1][1]));
    let outer = if n1 == 0 { None } else { Some(p.int(4)?) };
    match outer {
        None => {
            t.loops.push(rect.clone());
            t.domain_outer = true;
        }
        Some(ptr) => match curve_on_surface(model, ptr, p.line(4), tol, surface, &mut t) {
            Ok(l) => t.loops.push(l),
            Err(err) => {
                t.warnings.push((err.line, format!("{}; the outer loop is the surface's domain", err.text())));
                t.loops.push(rect.clone());
                t.domain_outer = true;
            }
        },
    }
    for k in 0..n2 {
        let ptr = p.int(5 + k)?;
        match curve_on_surface(model, ptr, p.line(5 + k), tol, surface, &mut t) {
            Ok(l) => t.loops.push(l),
            Err(err) => t.warnings.push((err.line, format!("{}; hole {k} left out", err.text()))),
        }
    }
    Ok(t)
}

/// A bounded 108 plane's loop: its bounding curve projected onto the plane.
pub fn plane_loop(model: &Model, e: &Entry, surface: &Surface, to_surface: DAffine3, tol: f64) -> R<Trims> {
    let p = model.params(e)?;
    let mut pieces = Vec::new();
    model_curve_pieces(model, p.int(5)?, p.line(5), 0, &mut pieces)?;
    let (segments, dist) = project_pieces(surface, to_surface, &pieces, tol);
    let mut t = Trims { curves: 1, projected: 1, max_projection_distance: dist, ..Trims::default() };
    t.loops.push(TrimLoop { segments });
    Ok(t)
}

/// A 143's loops: each of its 141 boundaries, from the parameter-space curves of its model
/// edges (reversed where SENSE = 2). Even-odd classification makes their order irrelevant.
pub fn bounded_loops(model: &Model, e: &Entry, domain: [[f64; 2]; 2], tol: f64) -> R<Trims> {
    let p = model.params(e)?;
    let n = p.count(3, 1 << 20)?;
    let mut t = Trims::default();
    for k in 0..n {
        match boundary(model, p.int(4 + k)?, p.line(4 + k), tol, &mut t) {
            Ok(l) => t.loops.push(l),
            Err(err) => t.warnings.push((err.line, format!("{}; boundary {k} left out", err.text()))),
        }
    }
    if t.loops.is_empty() {
        let rect = TrimLoop::rect(DVec2::new(domain[0][0], domain[1][0]), DVec2::new(domain[0][1], domain[1][1]));
        t.loops.push(rect);
        t.domain_outer = true;
    }
    Ok(t)
}

/// One 141 boundary as a loop.
fn boundary(model: &Model, ptr: i64, line: usize, tol: f64, curves: &mut Trims) -> R<TrimLoop> {
    let e = model.entry(ptr, line)?;
    if e.etype != 141 {
        return Err(EntityError::new(e.line, format!("143 boundary D {} is entity type {}, not 141", e.de, e.etype)));
    }
    let p = model.params(e)?;
    if p.int(1)? == 0 {
        let msg = format!("141 at D {} has only model-space curves (projecting them is not implemented)", e.de);
        return Err(EntityError::new(e.line, msg));
    }
    let n = p.count(4, 1 << 20)?;
    let mut segments = Vec::new();
    let mut at = 5;
    for _ in 0..n {
        let sense = p.int(at + 1)?;
        let k = p.count(at + 2, 1 << 16)?;
        let mut edge = Vec::new();
        for j in 0..k {
            param_curve(model, p.int(at + 3 + j)?, p.line(at + 3 + j), tol, 0, &mut edge, curves)?;
        }
        if sense == 2 {
            edge = TrimLoop { segments: edge }.reversed().segments;
        }
        segments.extend(edge);
        at += 3 + k;
    }
    if segments.is_empty() {
        return Err(EntityError::about(141, e.de, e.line, "no parameter-space curve"));
    }
    Ok(TrimLoop { segments })
}

/// A 142's parameter-space curve as a loop.
fn curve_on_surface(
    model: &Model,
    ptr: i64,
    line: usize,
    tol: f64,
    surface: Option<(&Surface, DAffine3)>,
    curves: &mut Trims,
) -> R<TrimLoop> {
    let e = model.entry(ptr, line)?;
    if e.etype != 142 {
        return Err(EntityError::new(e.line, format!("trim boundary D {} is entity type {}, not 142", e.de, e.etype)));
    }
    let p = model.params(e)?;
    let bptr = p.int(3)?;
    // A plane (108) has no parameterization in IGES: its curves are always projected.
    let on_plane = model.entry(p.int(2)?, p.line(2)).is_ok_and(|s| s.etype == 108);
    if bptr == 0 || on_plane {
        let Some((surface, to_surface)) = surface else {
            return Err(EntityError::new(e.line, format!("142 at D {} has no parameter-space curve", e.de)));
        };
        let mut pieces = Vec::new();
        model_curve_pieces(model, p.int(4)?, p.line(4), 0, &mut pieces)?;
        let (segments, dist) = project_pieces(surface, to_surface, &pieces, tol);
        curves.curves += 1;
        curves.projected += 1;
        curves.max_projection_distance = curves.max_projection_distance.max(dist);
        if segments.is_empty() {
            return Err(EntityError::about(142, e.de, e.line, "its model-space curve is empty"));
        }
        return Ok(TrimLoop { segments });
    }
    let mut segments = Vec::new();
    param_curve(model, bptr, p.line(3), tol, 0, &mut segments, curves)?;
    if segments.is_empty() {
        return Err(EntityError::about(142, e.de, e.line, "its parameter-space curve is empty"));
    }
    Ok(TrimLoop { segments })
}

pub fn param_curve(
    model: &Model,
    ptr: i64,
    line: usize,
    tol: f64,
    depth: usize,
    out: &mut Vec<TrimSegment>,
    curves: &mut Trims,
) -> R<()> {
    if depth > 16 {
        return Err(EntityError::new(line, "composite curves nested deeper than 16 (cyclic?)"));
    }
    let e = model.entry(ptr, line)?;
    let p = model.params(e)?;
    match e.etype {
        126 => {
            let c = NurbsCurve::from_params(&p)?;
            pieces_to_segments(&c.bezier_pieces(), &|x| c.eval(x), tol, out, curves);
        }
        112 => {
            let c = SplineCurve::from_params(&p)?;
            pieces_to_segments(&c.pieces(), &|x| c.eval(x), tol, out, curves);
        }
        110 => {
            let (a, b) = (DVec2::new(p.real(1)?, p.real(2)?), DVec2::new(p.real(4)?, p.real(5)?));
            out.push(TrimSegment::line(a, b));
            curves.curves += 1;
        }
        100 => {
            let c = DVec2::new(p.real(2)?, p.real(3)?);
            let (a, b) = (DVec2::new(p.real(4)?, p.real(5)?), DVec2::new(p.real(6)?, p.real(7)?));
            arc(c, a, b, out);
            curves.curves += 1;
        }
        104 => {
            let xf = model.transform(e)?;
            let at = |x: f64, y: f64| xf.transform_point3(glam::DVec3::new(x, y, 0.0)).truncate();
            let (f, span) = conic(&p)?;
            let mut segs = Vec::new();
            fit_curve(
                &|x| {
                    let q = f(x);
                    at(q.x, q.y)
                },
                span,
                tol,
                0,
                &mut segs,
            );
            for (seg, [a, b]) in segs {
                for k in 0..=16 {
                    let x = a + (b - a) * k as f64 / 16.0;
                    let q = f(x);
                    curves.max_error = curves.max_error.max((seg.eval(k as f64 / 16.0) - at(q.x, q.y)).length());
                }
                out.push(seg);
            }
            curves.curves += 1;
        }
        106 => {
            let xf = model.transform(e)?;
            let pts = copious_points(&p)?;
            let pts: Vec<DVec2> =
                pts.iter().map(|q| xf.transform_point3(glam::DVec3::new(q.x, q.y, 0.0)).truncate()).collect();
            out.extend(pts.windows(2).filter(|w| w[0] != w[1]).map(|w| TrimSegment::line(w[0], w[1])));
            if e.form == 63 && pts.len() > 2 && pts[0] != pts[pts.len() - 1] {
                out.push(TrimSegment::line(pts[pts.len() - 1], pts[0]));
            }
            curves.curves += 1;
        }
        102 => {
            let n = p.count(1, 1 << 20)?;
            for k in 0..n {
                param_curve(model, p.int(2 + k)?, p.line(2 + k), tol, depth + 1, out, curves)?;
            }
        }
        t => {
            let msg = format!("parameter-space curve D {} is entity type {t}, which is not supported yet", e.de);
            return Err(EntityError::new(e.line, msg));
        }
    }
    Ok(())
}

/// A parameter-space curve as a function of its own parameter.
type PlaneCurve = Box<dyn Fn(f64) -> DVec2>;

/// Entity 104 in standard position (IGES 5.3, 4.7): the arc from (X1, Y1) to (X2, Y2) as a
/// curve of a parameter `x` over a span: the angle of an ellipse (counter-clockwise), the
/// hyperbolic parameter of a hyperbola's branch, `x` or `y` along a parabola.
fn conic(p: &super::params::Params) -> R<(PlaneCurve, [f64; 2])> {
    let c: Vec<f64> = (1..=6).map(|i| p.real(i)).collect::<R<_>>()?;
    let (a, b, cc, d, ee, f) = (c[0], c[1], c[2], c[3], c[4], c[5]);
    let (p0, p1) = (DVec2::new(p.real(8)?, p.real(9)?), DVec2::new(p.real(10)?, p.real(11)?));
    let bad = |why: &str| Err(EntityError::about(104, p.de, p.line(1), why));
    let tiny = 1e-12 * c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let centred = b.abs() <= tiny && d.abs() <= tiny && ee.abs() <= tiny;
    if centred && a * cc > 0.0 && f * a < 0.0 {
        let (ra, rb) = ((-f / a).sqrt(), (-f / cc).sqrt());
        let ang = |q: DVec2| (q.y / rb).atan2(q.x / ra);
        let t0 = ang(p0);
        let mut t1 = ang(p1);
        while t1 <= t0 + 1e-12 {
            t1 += std::f64::consts::TAU;
        }
        return Ok((Box::new(move |t: f64| DVec2::new(ra * t.cos(), rb * t.sin())), [t0, t1]));
    }
    if centred && a * cc < 0.0 && f != 0.0 {
        if -f / a > 0.0 {
            let (ra, rb) = ((-f / a).sqrt(), (f / cc).sqrt());
            let sx = p0.x.signum();
            let (t0, t1) = ((p0.y / rb).asinh(), (p1.y / rb).asinh());
            return Ok((Box::new(move |t: f64| DVec2::new(sx * ra * t.cosh(), rb * t.sinh())), [t0, t1]));
        }
        let (ra, rb) = ((f / a).sqrt(), (-f / cc).sqrt());
        let sy = p0.y.signum();
        let (t0, t1) = ((p0.x / ra).asinh(), (p1.x / ra).asinh());
        return Ok((Box::new(move |t: f64| DVec2::new(ra * t.sinh(), sy * rb * t.cosh())), [t0, t1]));
    }
    if b.abs() <= tiny && a != 0.0 && ee != 0.0 && cc.abs() <= tiny && d.abs() <= tiny && f.abs() <= tiny {
        return Ok((Box::new(move |x: f64| DVec2::new(x, -a * x * x / ee)), [p0.x, p1.x]));
    }
    if b.abs() <= tiny && cc != 0.0 && d != 0.0 && a.abs() <= tiny && ee.abs() <= tiny && f.abs() <= tiny {
        return Ok((Box::new(move |y: f64| DVec2::new(-cc * y * y / d, y)), [p0.y, p1.y]));
    }
    bad("the conic is not in IGES standard position (A x^2 + C y^2 + F = 0 or a parabola A x^2 + E y = 0)")
}

/// Entity 106's points (forms 1-3, 11-13, 63): x and y of each.
fn copious_points(p: &super::params::Params) -> R<Vec<DVec2>> {
    let ip = p.int(1)?;
    let n = p.count(2, 1 << 22)?;
    let (first, stride) = match ip {
        1 => (4, 2),
        2 => (3, 3),
        3 => (3, 6),
        _ => return Err(EntityError::about(106, p.de, p.line(1), format!("interpretation flag {ip}"))),
    };
    if p.len() < first + stride * n {
        let msg = format!("106 at D {}: {n} points need {} parameters", p.de, first - 1 + stride * n);
        return Err(EntityError::new(p.last_line, msg));
    }
    (0..n).map(|k| Ok(DVec2::new(p.real(first + stride * k)?, p.real(first + stride * k + 1)?))).collect()
}

/// Converts a curve's rational Bézier pieces to trim segments, measuring the distance from
/// `exact` (the original curve by its own parameter) on 17 points a segment.
fn pieces_to_segments(
    pieces: &[CurvePiece],
    exact: &dyn Fn(f64) -> DVec2,
    tol: f64,
    out: &mut Vec<TrimSegment>,
    curves: &mut Trims,
) {
    let mut segs = Vec::new();
    for piece in pieces {
        curve_to_segments(piece, tol, &mut segs);
    }
    for (seg, [a, b]) in segs {
        for k in 0..=16 {
            let x = k as f64 / 16.0;
            curves.max_error = curves.max_error.max((seg.eval(x) - exact(a + (b - a) * x)).length());
        }
        out.push(seg);
    }
    curves.curves += 1;
}

/// A counter-clockwise circular arc from `a` to `b` about `c` (a full circle when they meet),
/// as exact rational quadratic pieces of at most 90 degrees.
fn arc(c: DVec2, a: DVec2, b: DVec2, out: &mut Vec<TrimSegment>) {
    let r = (a - c).length();
    let a0 = (a - c).to_angle();
    let mut a1 = (b - c).to_angle();
    while a1 <= a0 + 1e-12 {
        a1 += std::f64::consts::TAU;
    }
    let n = ((a1 - a0) / std::f64::consts::FRAC_PI_2).ceil().max(1.0) as usize;
    let da = (a1 - a0) / n as f64;
    for i in 0..n {
        let mut s = TrimSegment::arc(c, r, a0 + da * i as f64, a0 + da * (i + 1) as f64);
        // The file's end points, exactly.
        if i == 0 {
            s.p[0] = a;
        }
        if i == n - 1 && (b - c).length() == r {
            let k = s.p.len() - 1;
            s.p[k] = b;
        }
        out.push(s);
    }
}
