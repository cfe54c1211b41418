//! Faces (`ADVANCED_FACE`, `FACE_SURFACE`) to a surface and its trim loops.
//!
//! A face's bounds (`FACE_OUTER_BOUND`, `FACE_BOUND`) are `EDGE_LOOP`s of `ORIENTED_EDGE`s of
//! `EDGE_CURVE`s. Each edge runs from its start vertex to its end vertex along its curve
//! (backwards where `same_sense` is false, and again reversed where the oriented edge is), so
//! its parameter range comes from inverting its vertices on the curve (a closed curve from one
//! vertex goes all the way round). Its trim segments are, in order of preference:
//!
//! 1. the `PCURVE` on the face's surface of its `SURFACE_CURVE` / `SEAM_CURVE` (which shares
//!    the 3D curve's parameter), cut to that range exactly: lines, circles, ellipses and
//!    B-splines as exact rational Bézier segments. A seam curve has two pcurves on the same
//!    surface; the one that continues the loop is taken.
//! 2. else the 3D curve mapped into the surface's `(u, v)`: exactly where the map is affine
//!    (a line or conic on a plane), else by inverting points on the surface (in closed form
//!    for the analytic surfaces, Gauss-Newton for B-splines) and fitting cubic segments
//!    within the tolerance, with angles unwrapped along the loop.
//!
//! Gaps between consecutive edges in `(u, v)` (a pole's degenerate edge a file leaves out)
//! are closed by a line segment.

use std::f64::consts::TAU;

use glam::{DVec2, DVec3};
use renderer::trim::{TrimLoop, TrimSegment};

use super::entity::{Ent, Frame, Model};
use super::geometry::{Bounded, Curve, Elementary, StepSurface};
use crate::iges::convert::fit_curve;
use crate::iges::params::{EntityError, R};
use crate::iges::project::Inverter;
use crate::iges::surface::Surface;
use crate::iges::trim::Trims;

/// What kind of surface a face lies on, for mapping 3D points into its `(u, v)`.
#[derive(Clone, Debug)]
enum Kind {
    Plane(Frame),
    Cylinder(Frame),
    Cone(Frame),
    Sphere(Frame),
    Torus(Frame, f64),
    /// Axis point and direction, and a reference direction at angle 0.
    Revolution(DVec3, DVec3, DVec3, Box<Bounded>),
    Extrusion(Box<Bounded>, DVec3),
    /// B-splines: inverted on the surface itself.
    Free,
}

/// A face ready to convert.
pub struct Face {
    pub id: u64,
    pub line: usize,
    pub name: String,
    pub surface: StepSurface,
    pub trims: Trims,
}

/// One edge of a loop before its segments are chosen.
struct Edge {
    /// Candidate segment chains in the file's `(u, v)` (two for a seam).
    options: Vec<Vec<TrimSegment>>,
    /// Projected edges: the fit's error in `(u, v)` and the surface's distance from the curve.
    fit_error: f64,
    /// The error a fit that met its tolerance stays under.
    fit_bound: f64,
    distance: f64,
}

impl Kind {
    /// Which of the surface's parameters `(u, v)` are angles (ISO 10303-42): the file gives
    /// them in its plane-angle unit.
    fn angular(&self) -> [bool; 2] {
        let conic = |b: &Bounded| matches!(b.curve, Curve::Conic { .. });
        match self {
            Kind::Plane(_) | Kind::Free => [false, false],
            Kind::Cylinder(_) | Kind::Cone(_) => [true, false],
            Kind::Sphere(_) | Kind::Torus(..) => [true, true],
            Kind::Revolution(.., b) => [true, conic(b)],
            Kind::Extrusion(b, _) => [conic(b), false],
        }
    }
}

impl Model<'_> {
    fn kind(&self, id: u64, from: usize) -> R<Kind> {
        let inst = self.inst(id, from)?;
        match self.elementary(id, from, 0)? {
            Some((Elementary::Plane(f), _)) => return Ok(Kind::Plane(f)),
            Some((Elementary::Cylinder(f, _), _)) => return Ok(Kind::Cylinder(f)),
            Some((Elementary::Cone(f, ..), _)) => return Ok(Kind::Cone(f)),
            Some((Elementary::Sphere(f, _), _)) => return Ok(Kind::Sphere(f)),
            Some((Elementary::Torus(f, big, _), _)) => return Ok(Kind::Torus(f, big)),
            None => {}
        }
        if let Some(rec) = inst.part("SURFACE_OF_REVOLUTION") {
            let e = Ent { inst, rec };
            let b = self.curve(e.reference(1)?, e.line(), 0)?;
            let (p, d) = self.axis1(e.reference(2)?, e.line())?;
            // The angle is measured from the generatrix's own half-plane.
            let g = b.curve.eval(b.range.map_or(0.0, |r| 0.5 * (r[0] + r[1])));
            let x = (g - p - d * d.dot(g - p)).normalize_or_zero();
            let x = if x == DVec3::ZERO { d.any_orthonormal_vector() } else { x };
            return Ok(Kind::Revolution(p, d, x, Box::new(b)));
        }
        if let Some(rec) = inst.part("SURFACE_OF_LINEAR_EXTRUSION") {
            let e = Ent { inst, rec };
            let b = self.curve(e.reference(1)?, e.line(), 0)?;
            let v = self.ent(e.reference(2)?, e.line(), "VECTOR")?;
            let d = self.direction(v.reference(1)?, v.line())? * v.real(2)?;
            return Ok(Kind::Extrusion(Box::new(b), d));
        }
        Ok(Kind::Free)
    }

    /// The face's surface and trims; `tol` is relative to the trims' `(u, v)` extent.
    pub fn face(&self, id: u64, from: usize, tol: f64) -> R<Face> {
        let inst = self.inst(id, from)?;
        let rec = inst
            .part("ADVANCED_FACE")
            .or_else(|| inst.part("FACE_SURFACE"))
            .ok_or_else(|| EntityError::new(inst.line, format!("#{id} is {}, not a face", inst.type_name())))?;
        let e = Ent { inst, rec };
        let surface_id = e.reference(2)?;
        let kind = self.kind(surface_id, e.line())?;
        // A B-spline's own surface inverts projected points.
        let free = match kind {
            Kind::Free => Some(self.surface(surface_id, e.line(), &[DVec2::ZERO])?),
            _ => None,
        };
        let inverter = free.as_ref().map(|s| Inverter::new(&s.surface));
        let mut warnings = Vec::new();
        let mut loops_uv: Vec<Vec<Edge>> = Vec::new();
        let mut projected = 0;
        let mut curves = 0;
        let (mut fit_error, mut distance) = (0.0f64, 0.0f64);
        for b in e.refs(1)? {
            let bound = self.inst(b, e.line())?;
            let Some(brec) = bound.part("FACE_OUTER_BOUND").or_else(|| bound.part("FACE_BOUND")) else {
                warnings.push((bound.line, format!("#{b} {} is not a face bound; left out", bound.type_name())));
                continue;
            };
            let be = Ent { inst: bound, rec: brec };
            let lp = self.inst(be.reference(1)?, be.line())?;
            if lp.is("VERTEX_LOOP") {
                continue;
            }
            let Some(lrec) = lp.part("EDGE_LOOP") else {
                warnings.push((lp.line, format!("#{} {} is not an edge loop; left out", lp.id, lp.type_name())));
                continue;
            };
            let le = Ent { inst: lp, rec: lrec };
            let mut edges = Vec::new();
            // Where the loop has got to in (u, v): projected edges continue from it (which
            // side of a seam, which turn of an angle).
            let mut at = DVec2::NAN;
            let free_surface = free.as_ref().map(|s| &s.surface);
            for oe in le.refs(1)? {
                match self.edge(oe, le.line(), surface_id, &kind, (inverter.as_ref(), free_surface, at), tol) {
                    Ok((edge, was_projected)) => {
                        if let Some(end) = edge.options.first().and_then(|o| o.last()).map(TrimSegment::end) {
                            at = end;
                        }
                        if edge.fit_error > 0.0 && edge.fit_error >= edge.fit_bound {
                            let msg = format!(
                                "#{oe}: its curve maps into the surface's (u, v) only within {:.2e} (jumps across a pole or seam?)",
                                edge.fit_error
                            );
                            warnings.push((self.inst(oe, le.line())?.line, msg));
                        }
                        curves += 1;
                        fit_error = fit_error.max(edge.fit_error);
                        distance = distance.max(edge.distance);
                        projected += usize::from(was_projected);
                        edges.push(edge);
                    }
                    Err(err) => warnings.push((err.line, format!("{}; the edge is left out of its loop", err.text()))),
                }
            }
            if !edges.is_empty() {
                loops_uv.push(edges);
            }
        }
        let mut loops: Vec<TrimLoop> = loops_uv.into_iter().map(choose).filter(|l| !l.segments.is_empty()).collect();
        close_across_seam(&mut loops);
        let uv: Vec<DVec2> = loops
            .iter()
            .flat_map(|l| l.segments.iter().flat_map(|s| (0..=8).map(|k| s.eval(k as f64 / 8.0))))
            .collect();
        let surface = match free {
            Some(s) => s,
            None => self.surface(surface_id, e.line(), &uv)?,
        };
        let mut t = Trims {
            curves,
            projected,
            warnings,
            max_error: fit_error,
            max_projection_distance: distance,
            ..Trims::default()
        };
        // The file's (u, v) to the surface's (s, t): a swap at most, exact.
        for l in &mut loops {
            for s in &mut l.segments {
                s.p.iter_mut().for_each(|q| *q = surface.map.apply(*q));
            }
        }
        if loops.is_empty() {
            let d = surface.surface.domain();
            loops.push(TrimLoop::rect(DVec2::new(d[0][0], d[1][0]), DVec2::new(d[0][1], d[1][1])));
            t.domain_outer = true;
        }
        t.loops = loops;
        Ok(Face { id, line: inst.line, name: e.text(0).to_string(), surface, trims: t })
    }

    /// An oriented edge's candidate segment chains in the face's `(u, v)`, and whether they
    /// were projected.
    fn edge(
        &self,
        id: u64,
        from: usize,
        surface_id: u64,
        kind: &Kind,
        (inverter, free, at): (Option<&Inverter>, Option<&Surface>, DVec2),
        tol: f64,
    ) -> R<(Edge, bool)> {
        let oe = self.ent(id, from, "ORIENTED_EDGE")?;
        let forward = oe.boolean(4)?;
        let ec = self.ent(oe.reference(3)?, oe.line(), "EDGE_CURVE")?;
        let vertex = |k: usize| -> R<DVec3> {
            let v = self.ent(ec.reference(k)?, ec.line(), "VERTEX_POINT")?;
            self.point(v.reference(1)?, v.line())
        };
        let (v0, v1) = (vertex(1)?, vertex(2)?);
        let geometry = ec.reference(3)?;
        let same_sense = ec.boolean(4)?;
        let b = self.curve(geometry, ec.line(), 0)?;
        // The edge's range of the curve's parameter, in the direction it runs.
        let (mut t0, mut t1) = (b.curve.param_of(v0), b.curve.param_of(v1));
        if let Some([a, z]) = b.range {
            // A trimmed curve: its own ends where the vertices sit on them.
            if (b.curve.eval(a) - v0).length() <= (b.curve.eval(t0) - v0).length() + 1e-9 {
                t0 = a;
            }
            if (b.curve.eval(z) - v1).length() <= (b.curve.eval(t1) - v1).length() + 1e-9 {
                t1 = z;
            }
        }
        let closed_loop = (v0 - v1).length() <= 1e-9 * (1.0 + v0.length());
        match b.curve.period() {
            Some(p) => {
                if same_sense {
                    while t1 <= t0 + 1e-12 {
                        t1 += p;
                    }
                    if closed_loop {
                        t1 = t0 + p;
                    }
                } else {
                    while t1 >= t0 - 1e-12 {
                        t1 -= p;
                    }
                    if closed_loop {
                        t1 = t0 - p;
                    }
                }
            }
            None => {
                if let Curve::Nurbs(c) = &b.curve
                    && closed_loop
                {
                    let [a, z] = c.domain();
                    (t0, t1) = if same_sense { (a, z) } else { (z, a) };
                }
            }
        }
        if !forward {
            (t0, t1) = (t1, t0);
        }
        // Pcurves on this surface.
        let mut options = Vec::new();
        let inst = self.inst(geometry, ec.line())?;
        let assoc = inst
            .records
            .iter()
            .find(|r| matches!(r.name.as_str(), "SURFACE_CURVE" | "SEAM_CURVE" | "INTERSECTION_CURVE"));
        if let Some(rec) = assoc {
            let sc = Ent { inst, rec };
            for pc in sc.refs(2)? {
                let Some(pe) = self.inst(pc, sc.line())?.part("PCURVE") else { continue };
                let pe = Ent { inst: self.inst(pc, sc.line())?, rec: pe };
                if pe.reference(1)? != surface_id {
                    continue;
                }
                let dr = self.ent(pe.reference(2)?, pe.line(), "DEFINITIONAL_REPRESENTATION")?;
                let items = dr.refs(1)?;
                let Some(&c2) = items.first() else { return Err(dr.err("no curve")) };
                let c2 = self.curve(c2, dr.line(), 0)?;
                // The pcurve shares the edge curve's parameter as the file writes it: a
                // conic's in the file's angle unit (ISO 10303-41 plane_angle_measure), while
                // the reader keeps every angle in radians.
                let conic = |c: &Curve| if matches!(c, Curve::Conic { .. }) { self.angle } else { 1.0 };
                let f = conic(&c2.curve) / conic(&b.curve);
                let mut segs = Vec::new();
                c2.curve.segments(t0 * f, t1 * f, tol, &mut segs);
                // Its coordinates in the surface's angle directions, in radians too (exact: a
                // scaling of the control points).
                let [su, sv] = kind.angular().map(|a| if a { self.angle } else { 1.0 });
                if (su, sv) != (1.0, 1.0) {
                    segs.iter_mut().flat_map(|s| s.p.iter_mut()).for_each(|q| *q *= DVec2::new(su, sv));
                }
                options.push(segs);
            }
        }
        if !options.is_empty() {
            return Ok((Edge { options, fit_error: 0.0, fit_bound: f64::INFINITY, distance: 0.0 }, false));
        }
        let p = project(&b.curve, [t0, t1], kind, (inverter, free, at), tol);
        Ok((Edge { options: vec![p.segs], fit_error: p.fit_error, fit_bound: p.fit_bound, distance: p.distance }, true))
    }
}

/// A 3D curve over `[t0, t1]` in the surface's `(u, v)`.
fn project(
    c: &Curve,
    [t0, t1]: [f64; 2],
    kind: &Kind,
    (inverter, free, at): (Option<&Inverter>, Option<&Surface>, DVec2),
    tol: f64,
) -> Projected {
    // Exact on a plane: lines and conics stay what they are under the plane's isometry.
    if let Kind::Plane(f) = kind {
        let local = |p: DVec3| {
            let q = f.local(p);
            DVec3::new(q.x, q.y, 0.0)
        };
        let exact = match c {
            Curve::Line { p, d } => {
                let (a, b) = (local(*p + *d * t0), local(*p + *d * t1));
                Some(vec![TrimSegment::line(a.truncate(), b.truncate())])
            }
            Curve::Conic { f: cf, a, b } if cf.z.cross(f.z).length() < 1e-12 => {
                let o = local(cf.o);
                let x = local(cf.o + cf.x) - o;
                let y = local(cf.o + cf.y) - o;
                let g = Frame { o, x, y, z: DVec3::Z };
                let mut out = Vec::new();
                Curve::Conic { f: g, a: *a, b: *b }.segments(t0, t1, tol, &mut out);
                Some(out)
            }
            _ => None,
        };
        if let Some(segs) = exact {
            return Projected { segs, fit_error: 0.0, fit_bound: f64::INFINITY, distance: 0.0 };
        }
    }
    // `near`: the answer for a nearby point (NaN: none; a B-spline's grid gives the start).
    let uv = |p: DVec3, near: DVec2| -> DVec2 {
        let wrap = |a: f64, near: f64| if near.is_finite() { a + TAU * ((near - a) / TAU).round() } else { a };
        let q = match kind {
            Kind::Plane(f) => {
                let l = f.local(p);
                return DVec2::new(l.x, l.y);
            }
            // On the axis (a cone's apex, a sphere's pole) any angle is the point's: NaN, for
            // the neighbours to decide.
            Kind::Cylinder(f) | Kind::Cone(f) => {
                let l = f.local(p);
                let u = if l.x.hypot(l.y) <= 1e-9 * (1.0 + l.length()) { f64::NAN } else { l.y.atan2(l.x) };
                DVec2::new(u, l.z)
            }
            Kind::Sphere(f) => {
                let l = f.local(p);
                let u = if l.x.hypot(l.y) <= 1e-9 * (1.0 + l.length()) { f64::NAN } else { l.y.atan2(l.x) };
                DVec2::new(u, l.z.atan2(l.x.hypot(l.y)))
            }
            Kind::Torus(f, big) => {
                let l = f.local(p);
                let v = l.z.atan2(l.x.hypot(l.y) - big);
                return DVec2::new(wrap(l.y.atan2(l.x), near.x), wrap(v, near.y));
            }
            Kind::Revolution(o, d, x, b) => {
                let r = p - *o;
                let y = d.cross(*x);
                let u = r.dot(y).atan2(r.dot(*x));
                // Rotate back into the generatrix's half-plane.
                let (s, co) = (-u).sin_cos();
                let back = *o + r * co + d.cross(r) * s + *d * (d.dot(r) * (1.0 - co));
                let u = wrap(u, near.x);
                let v = b.curve.param_of(back);
                let v = if b.curve.period().is_some() { wrap(v, near.y) } else { v };
                return DVec2::new(u, v);
            }
            Kind::Extrusion(b, d) => {
                let c = &b.curve;
                // A B-spline directrix is evaluated within its domain only (beyond it the
                // parameter is clamped, and a step that left it could never come back).
                let [lo, hi] = match c {
                    Curve::Nurbs(n) => n.domain(),
                    _ => [f64::NEG_INFINITY, f64::INFINITY],
                };
                let dn = d.normalize_or_zero();
                // Distance of p from the line C(u) + R d.
                let off = |u: f64| {
                    let r = p - c.eval(u);
                    (r - dn * dn.dot(r)).length()
                };
                // Gauss-Newton on |C(u) + v d - p|^2 from (u, v).
                let solve = |mut u: f64, mut v: f64| {
                    for _ in 0..32 {
                        let h = 1e-7 * (1.0 + u.abs());
                        let (a, z) = ((u - h).max(lo), (u + h).min(hi));
                        let cu = (c.eval(z) - c.eval(a)) / (z - a);
                        let r = p - c.eval(u) - *d * v;
                        let (a, bb, cc) = (cu.dot(cu), cu.dot(*d), d.dot(*d));
                        let det = a * cc - bb * bb;
                        if !det.is_normal() {
                            break;
                        }
                        let (gu, gv) = (cu.dot(r), d.dot(r));
                        let (du, dv) = ((cc * gu - bb * gv) / det, (a * gv - bb * gu) / det);
                        let next = (u + du).clamp(lo, hi);
                        let moved = (next - u).abs();
                        u = next;
                        v += dv;
                        if moved <= 1e-13 * (1.0 + u.abs()) && dv.abs() <= 1e-13 * (1.0 + v.abs()) {
                            break;
                        }
                    }
                    let v = dn.dot(p - c.eval(u)) / d.length().max(1e-300);
                    (u, v, off(u))
                };
                // From the nearby answer, and where that does not reach the point and stopped
                // at an end of the domain (or there is none) from the best of a scan along
                // the curve.
                let close = 1e-9 * (1.0 + p.length());
                let mut best = if near.is_finite() { solve(near.x, near.y) } else { (0.0, 0.0, f64::INFINITY) };
                if best.2 > close && (!near.is_finite() || best.0 <= lo || best.0 >= hi) {
                    let [a, z] = if lo.is_finite() { [lo, hi] } else { [c.param_of(p) - 3.2, c.param_of(p) + 3.2] };
                    let u0 = (0..=64)
                        .map(|k| a + (z - a) * k as f64 / 64.0)
                        .min_by(|x, y| off(*x).total_cmp(&off(*y)))
                        .unwrap_or(a);
                    let other = solve(u0, 0.0);
                    if other.2 < best.2 {
                        best = other;
                    }
                }
                let u = if c.period().is_some() { wrap(best.0, near.x) } else { best.0 };
                return DVec2::new(u, best.1);
            }
            Kind::Free => {
                let (Some(inv), Some(surf)) = (inverter, free) else { return DVec2::ZERO };
                let residual = |q: &DVec2| (surf.eval(q.x, q.y) - p).length_squared();
                if !near.is_finite() {
                    return free_params(surf, inv.invert(p, inv.start(p)), p);
                }
                // From the nearby answer; the grid's start only where that is not on the
                // curve (a jump to another sheet), and where both are as near (a closed
                // surface's seam) the one that continues.
                let a = inv.invert(p, near);
                let close = (1e-7 * (1.0 + p.length())).powi(2);
                if residual(&a) <= close {
                    return free_params(surf, a, p);
                }
                let b = inv.invert(p, inv.start(p));
                let slack = (1e-9 * (1.0 + p.length())).powi(2);
                let (ra, rb) = (residual(&a), residual(&b));
                let q = if ra <= rb + slack { a } else { b };
                return free_params(surf, q, p);
            }
        };
        DVec2::new(wrap(q.x, near.x), q.y)
    };
    let n = 64;
    let mut samples = Vec::with_capacity(n + 1);
    let mut last = at;
    for k in 0..=n {
        let t = t0 + (t1 - t0) * k as f64 / n as f64;
        let q = uv(c.eval(t), last);
        samples.push(q);
        last = DVec2::new(if q.x.is_finite() { q.x } else { last.x }, if q.y.is_finite() { q.y } else { last.y });
    }
    // A parameter a pole leaves free takes its neighbour's value (the curve's limit there).
    for axis in 0..2 {
        let Some(first) = samples.iter().position(|q| q[axis].is_finite()) else {
            // The whole edge lies on a pole: nothing in (u, v); the loop closes the gap.
            return Projected { segs: Vec::new(), fit_error: 0.0, fit_bound: f64::INFINITY, distance: 0.0 };
        };
        let mut v = samples[first][axis];
        for q in &mut samples {
            if q[axis].is_finite() {
                v = q[axis];
            } else {
                q[axis] = v;
            }
        }
    }
    let f = |x: f64| {
        let k = (x.clamp(0.0, 1.0) * n as f64).round() as usize;
        let q = uv(c.eval(t0 + (t1 - t0) * x), samples[k]);
        DVec2::new(if q.x.is_finite() { q.x } else { samples[k].x }, if q.y.is_finite() { q.y } else { samples[k].y })
    };
    let scale = samples
        .iter()
        .fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(lo, hi), q| (lo.min(*q), hi.max(*q)));
    let extent = (scale.1 - scale.0).length().max(1e-9);
    let mut fitted = Vec::new();
    fit_curve(&f, [0.0, 1.0], tol * extent, 0, &mut fitted);
    let (mut fit_error, mut distance) = (0.0f64, 0.0f64);
    for (seg, [a, b]) in &fitted {
        for k in 0..=8 {
            let x = k as f64 / 8.0;
            let want = f(a + (b - a) * x);
            let got = seg.eval(x);
            fit_error = fit_error.max((got - want).length());
            if let Some(surf) = free {
                distance =
                    distance.max((surf.eval(got.x, got.y) - c.eval(t0 + (t1 - t0) * (a + (b - a) * x))).length());
            }
        }
    }
    Projected { segs: fitted.into_iter().map(|(s, _)| s).collect(), fit_error, fit_bound: 4.0 * tol * extent, distance }
}

/// `q` with the parameter NaN that the surface does not depend on at `q` (a pole: a
/// boundary collapsed to the point `p`).
fn free_params(surf: &Surface, q: DVec2, p: DVec3) -> DVec2 {
    let d = surf.domain();
    let eps = 1e-9 * (1.0 + p.length());
    let moved = |du: f64, dv: f64| {
        let a = DVec2::new((q.x - du).max(d[0][0]), (q.y - dv).max(d[1][0]));
        let b = DVec2::new((q.x + du).min(d[0][1]), (q.y + dv).min(d[1][1]));
        (surf.eval(a.x, a.y) - surf.eval(b.x, b.y)).length()
    };
    let (hu, hv) = (1e-4 * (d[0][1] - d[0][0]), 1e-4 * (d[1][1] - d[1][0]));
    DVec2::new(if moved(hu, 0.0) <= eps { f64::NAN } else { q.x }, if moved(0.0, hv) <= eps { f64::NAN } else { q.y })
}

/// A projected edge: its segments, their largest distance from the inverted curve in
/// `(u, v)`, and (B-spline surfaces) the surface's largest distance from the 3D curve.
struct Projected {
    segs: Vec<TrimSegment>,
    fit_error: f64,
    fit_bound: f64,
    distance: f64,
}

/// Picks each edge's option (a seam's pcurve) that continues the loop best, closing gaps.
fn choose(edges: Vec<Edge>) -> TrimLoop {
    let ends = |c: &[TrimSegment]| -> Option<(DVec2, DVec2)> { Some((c.first()?.start(), c.last()?.end())) };
    let n = edges.len();
    let mut best: Option<(f64, Vec<usize>)> = None;
    // Every option of the first edge as the start; greedy after it.
    for first in 0..edges[0].options.len() {
        let mut pick = vec![first];
        let mut gap = 0.0;
        let mut at = ends(&edges[0].options[first]).map(|e| e.1);
        for e in edges.iter().skip(1) {
            let (k, g) = (0..e.options.len())
                .map(|k| {
                    let g = match (at, ends(&e.options[k])) {
                        (Some(a), Some((s, _))) => (a - s).length(),
                        _ => 0.0,
                    };
                    (k, g)
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, 0.0));
            gap += g;
            pick.push(k);
            at = ends(&e.options[k]).map(|e| e.1).or(at);
        }
        if let (Some(a), Some((s, _))) = (at, ends(&edges[0].options[first])) {
            gap += (a - s).length();
        }
        if best.as_ref().is_none_or(|b| gap < b.0) {
            best = Some((gap, pick));
        }
    }
    let pick = best.map(|b| b.1).unwrap_or_else(|| vec![0; n]);
    let mut segments: Vec<TrimSegment> = Vec::new();
    let mut all = Vec::new();
    for (e, &k) in edges.iter().zip(&pick) {
        all.extend(e.options[k].iter().cloned());
    }
    let extent = all
        .iter()
        .flat_map(|s| s.p.iter())
        .fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(lo, hi), q| (lo.min(*q), hi.max(*q)));
    let eps = 1e-9 * (extent.1 - extent.0).length().max(1e-300);
    for s in all {
        if let Some(last) = segments.last()
            && (last.end() - s.start()).length() > eps
        {
            segments.push(TrimSegment::line(last.end(), s.start()));
        }
        segments.push(s);
    }
    if let (Some(a), Some(b)) = (segments.last().map(TrimSegment::end), segments.first().map(TrimSegment::start))
        && (a - b).length() > eps
        && !across_seam(a, b)
    {
        segments.push(TrimSegment::line(a, b));
    }
    TrimLoop { segments }
}

/// Whether a loop's ends differ by a whole turn in `u` (a loop round a periodic surface).
fn across_seam(a: DVec2, b: DVec2) -> bool {
    let du = (a.x - b.x).abs();
    (du - TAU).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6 * (1.0 + a.y.abs())
}

/// Loops that go once round a periodic surface (a band between two circles with no seam
/// edge) are open in `(u, v)`: two of them become one closed loop through the seam, one is
/// closed along its own ends.
fn close_across_seam(loops: &mut Vec<TrimLoop>) {
    let open: Vec<usize> = (0..loops.len())
        .filter(|&k| {
            let l = &loops[k];
            match (l.segments.first(), l.segments.last()) {
                (Some(f), Some(z)) => across_seam(z.end(), f.start()),
                _ => false,
            }
        })
        .collect();
    if open.len() == 2 {
        let b = loops.remove(open[1]);
        let a = &mut loops[open[0]];
        let (a_end, a_start) = (a.segments.last().map(TrimSegment::end), a.segments.first().map(TrimSegment::start));
        let (Some(ae), Some(as_)) = (a_end, a_start) else { return };
        // B runs the other way round; shift it by whole turns to start where A ends.
        let mut b = b;
        let bs = b.segments[0].start();
        let be = b.segments[b.segments.len() - 1].end();
        if (be.x - bs.x).signum() == (ae.x - as_.x).signum() {
            b = b.reversed();
        }
        let bs = b.segments[0].start();
        let shift = TAU * ((ae.x - bs.x) / TAU).round();
        for s in &mut b.segments {
            s.p.iter_mut().for_each(|q| q.x += shift);
        }
        let (bs, be) = (b.segments[0].start(), b.segments[b.segments.len() - 1].end());
        a.segments.push(TrimSegment::line(ae, bs));
        a.segments.extend(b.segments);
        a.segments.push(TrimSegment::line(be, as_));
    } else {
        for k in open {
            let l = &mut loops[k];
            let (a, b) = (l.segments[l.segments.len() - 1].end(), l.segments[0].start());
            l.segments.push(TrimSegment::line(a, b));
        }
    }
}
