//! STEP curves and surfaces (ISO 10303-42) in the importer's own terms.
//!
//! Curves (3D, and 2D in a pcurve's parameter space as z = 0): `LINE`, `CIRCLE`, `ELLIPSE`,
//! `B_SPLINE_CURVE_WITH_KNOTS` (also in the rational complex form, and the quasi-uniform,
//! uniform and Bézier variants), `TRIMMED_CURVE`, and `SURFACE_CURVE` / `SEAM_CURVE` (their
//! 3D curve). Each evaluates at its own parameter, inverts a point to its parameter, and (2D)
//! gives the exact rational Bézier trim segments of a parameter range.
//!
//! Surfaces become [`Surface`]s the IGES conversion makes exact rational patches of:
//! `B_SPLINE_SURFACE_WITH_KNOTS` (and its variants) and `PLANE` as NURBS in the file's own
//! `(u, v)`; `CYLINDRICAL_SURFACE`, `CONICAL_SURFACE`, `SPHERICAL_SURFACE`,
//! `TOROIDAL_SURFACE` and `SURFACE_OF_REVOLUTION` as surfaces of revolution (the file's `u`
//! is the angle, traced exactly along rational quadratic arcs, trimmed in the file's angles);
//! `SURFACE_OF_LINEAR_EXTRUSION` as the exact NURBS of degree 1 along the extrusion. A
//! [`StMap`] maps the file's `(u, v)` to the surface's `(s, t)`: a swap for revolutions. Where
//! a direction of the surface is a circle's rational arcs (a sphere's or torus's meridian, an
//! extruded circle) the surface takes the file's angle there ([`AngleS`]), its patches mapping
//! it exactly ([`renderer::trim::arc_angle`]), so trims stay in the file's angles.

use std::f64::consts::{FRAC_PI_2, TAU};

use glam::{DVec2, DVec3};
use renderer::trim::TrimSegment;

use super::entity::{Ent, Frame, Model};
use super::part21::Value;
use crate::iges::convert::curve_to_segments;
use crate::iges::nurbs::{CurvePiece, H, NurbsCurve, NurbsSurface};
use crate::iges::params::{EntityError, R};
use crate::iges::surface::{AngleS, ArcKnots, Generatrix, Revolution, Surface};

/// A curve at its own parameter.
#[derive(Clone, Debug)]
pub enum Curve {
    /// `p + t d`.
    Line {
        p: DVec3,
        d: DVec3,
    },
    /// `o + a cos(t) x + b sin(t) y` (`t` in radians).
    Conic {
        f: Frame,
        a: f64,
        b: f64,
    },
    Nurbs(NurbsCurve),
}

const DEPTH: usize = 16;

impl Curve {
    pub fn eval(&self, t: f64) -> DVec3 {
        match self {
            Curve::Line { p, d } => *p + *d * t,
            Curve::Conic { f, a, b } => f.o + f.x * (a * t.cos()) + f.y * (b * t.sin()),
            Curve::Nurbs(c) => c.eval3(t),
        }
    }

    /// The period of a closed curve's parameter.
    pub fn period(&self) -> Option<f64> {
        matches!(self, Curve::Conic { .. }).then_some(TAU)
    }

    /// The parameter of the curve point nearest `p` (a conic's in `[0, 2 pi)`).
    pub fn param_of(&self, p: DVec3) -> f64 {
        match self {
            Curve::Line { p: o, d } => (p - *o).dot(*d) / d.length_squared().max(1e-300),
            Curve::Conic { f, a, b } => {
                let q = f.local(p);
                (q.y / b).atan2(q.x / a).rem_euclid(TAU)
            }
            Curve::Nurbs(c) => {
                let [lo, hi] = c.domain();
                // Edges mostly end where their curves do.
                let near = 1e-12 * (1.0 + p.length());
                for t in [lo, hi] {
                    if (c.eval3(t) - p).length() <= near {
                        return t;
                    }
                }
                let n = 16 * c.pts.len().max(4);
                let mut best = lo;
                let mut bd = f64::INFINITY;
                for k in 0..=n {
                    let t = lo + (hi - lo) * k as f64 / n as f64;
                    let d = (c.eval3(t) - p).length_squared();
                    if d < bd {
                        (best, bd) = (t, d);
                    }
                }
                // Newton on (C(t) - p) . C'(t) = 0 with difference derivatives.
                let h = (hi - lo) * 1e-7;
                let mut t = best;
                for _ in 0..20 {
                    let f = |t: f64| {
                        let d1 = (c.eval3((t + h).min(hi)) - c.eval3((t - h).max(lo))) / (2.0 * h);
                        ((c.eval3(t) - p).dot(d1), d1)
                    };
                    let (g, d1) = f(t);
                    let (g2, _) = f((t + h).min(hi));
                    let dg = (g2 - g) / h;
                    if !dg.is_normal() || d1 == DVec3::ZERO {
                        break;
                    }
                    let next = (t - g / dg).clamp(lo, hi);
                    let moved = (next - t).abs();
                    t = next;
                    if moved < h * 1e-3 {
                        break;
                    }
                }
                if (c.eval3(t) - p).length_squared() <= bd { t } else { best }
            }
        }
    }

    /// The exact trim segments of the 2D curve over `[t0, t1]` (in either direction).
    pub fn segments(&self, t0: f64, t1: f64, tol: f64, out: &mut Vec<TrimSegment>) {
        let (a, b) = (t0.min(t1), t0.max(t1));
        let mut segs = Vec::new();
        match self {
            Curve::Line { .. } => segs.push(TrimSegment::line(self.eval(a).truncate(), self.eval(b).truncate())),
            Curve::Conic { f, a: ra, b: rb } => {
                // At most one turn (a file's absurd trimming range cannot make millions of arcs).
                let b = b.min(a + TAU);
                let n = ((b - a) / FRAC_PI_2 - 1e-9).ceil().max(1.0) as usize;
                let map = |q: DVec2| (f.o + f.x * (ra * q.x) + f.y * (rb * q.y)).truncate();
                for k in 0..n {
                    let (x0, x1) = (a + (b - a) * k as f64 / n as f64, a + (b - a) * (k + 1) as f64 / n as f64);
                    let mut s = TrimSegment::arc(DVec2::ZERO, 1.0, x0, x1);
                    s.p.iter_mut().for_each(|q| *q = map(*q));
                    segs.push(s);
                }
            }
            Curve::Nurbs(c) => {
                for piece in c.bezier_pieces() {
                    let [s0, s1] = piece.span;
                    if s1 <= a || s0 >= b || s1 <= s0 {
                        continue;
                    }
                    let (x0, x1) = ((a.max(s0) - s0) / (s1 - s0), (b.min(s1) - s0) / (s1 - s0));
                    let h: Vec<DVec3> = piece.pts.iter().map(|q| DVec3::new(q[0], q[1], q[3])).collect();
                    let right = if x0 > 0.0 { renderer::trim::split_homogeneous(&h, x0).1 } else { h };
                    let mid = if x1 < 1.0 {
                        renderer::trim::split_homogeneous(&right, (x1 - x0) / (1.0 - x0)).0
                    } else {
                        right
                    };
                    let pts: Vec<H> = mid.iter().map(|q| [q.x, q.y, 0.0, q.z]).collect();
                    let mut cut = Vec::new();
                    curve_to_segments(&CurvePiece { pts, span: [a.max(s0), b.min(s1)] }, tol, &mut cut);
                    segs.extend(cut.into_iter().map(|(s, _)| s));
                }
            }
        }
        if t1 < t0 {
            segs.reverse();
            segs.iter_mut().for_each(|s| *s = s.reversed());
        }
        out.extend(segs);
    }
}

/// A curve and the part of its parameter range a `TRIMMED_CURVE` keeps (`None`: all of it).
#[derive(Clone, Debug)]
pub struct Bounded {
    pub curve: Curve,
    pub range: Option<[f64; 2]>,
}

/// Knots from multiplicities.
fn expand_knots(e: &Ent, mults: &[i64], knots: &[f64]) -> R<Vec<f64>> {
    if mults.len() != knots.len() || mults.iter().any(|m| !(1..=64).contains(m)) {
        return Err(e.err(format!(
            "{} knot multiplicities for {} knots, or one out of 1..64",
            mults.len(),
            knots.len()
        )));
    }
    let mut out = Vec::new();
    for (k, &m) in knots.iter().zip(mults) {
        if !k.is_finite() || out.last().is_some_and(|l| k < l) {
            return Err(e.err("knots that decrease or are not numbers"));
        }
        out.extend(std::iter::repeat_n(*k, m as usize));
    }
    Ok(out)
}

/// Knots of a uniform, quasi-uniform or Bézier B-spline of `n` control points.
fn implied_knots(kind: &str, deg: usize, n: usize) -> Vec<f64> {
    match kind {
        "UNIFORM" => (0..n + deg + 1).map(|k| k as f64 - deg as f64).collect(),
        "BEZIER" => {
            // Pieces of deg + 1 points sharing ends.
            let pieces = (n - 1) / deg.max(1);
            let mut k = vec![0.0; deg + 1];
            for p in 1..pieces {
                k.extend(std::iter::repeat_n(p as f64, deg));
            }
            k.extend(std::iter::repeat_n(pieces.max(1) as f64, deg + 1));
            k
        }
        _ => {
            let inner = n - deg - 1;
            let mut k = vec![0.0; deg + 1];
            k.extend((1..=inner).map(|i| i as f64));
            k.extend(std::iter::repeat_n(inner as f64 + 1.0, deg + 1));
            k
        }
    }
}

fn check_knots(e: &Ent, knots: &[f64], deg: usize, n: usize) -> R<()> {
    if deg == 0 || deg > renderer::geometry::rational_patch::MAX_DEGREE {
        return Err(e.err(format!("degree {deg} (1 to {} are traced)", renderer::geometry::rational_patch::MAX_DEGREE)));
    }
    if n <= deg || knots.len() != n + deg + 1 {
        return Err(e.err(format!(
            "{n} control points of degree {deg} need {} knots, not {}",
            n + deg + 1,
            knots.len()
        )));
    }
    if knots[deg] >= knots[n] {
        return Err(e.err("an empty knot domain"));
    }
    Ok(())
}

fn weights_ok(e: &Ent, w: &[f64]) -> R<()> {
    if w.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
        return Err(e.err("a weight that is not a positive number"));
    }
    Ok(())
}

/// The name of the B-spline subtype an instance carries, and its record.
fn bspline_kind<'a>(inst: &'a super::part21::Instance, base: &str) -> Option<(&'static str, Ent<'a>)> {
    for (kind, suffix) in [("KNOTS", "_WITH_KNOTS"), ("UNIFORM", ""), ("QUASI_UNIFORM", ""), ("BEZIER", "")] {
        let name = match kind {
            "KNOTS" => format!("{base}{suffix}"),
            "UNIFORM" => format!("UNIFORM_{}", base.trim_start_matches("B_SPLINE_")),
            "QUASI_UNIFORM" => format!("QUASI_UNIFORM_{}", base.trim_start_matches("B_SPLINE_")),
            _ => format!("BEZIER_{}", base.trim_start_matches("B_SPLINE_")),
        };
        if let Some(rec) = inst.part(&name) {
            return Some((kind, Ent { inst, rec }));
        }
    }
    None
}

impl Model<'_> {
    /// A B-spline curve: the simple forms or the complex (rational) one.
    fn bspline_curve(&self, id: u64, from: usize) -> R<NurbsCurve> {
        let inst = self.inst(id, from)?;
        let Some((kind, sub)) = bspline_kind(inst, "B_SPLINE_CURVE") else {
            return Err(EntityError::new(inst.line, format!("#{id} {} is not a B-spline curve", inst.type_name())));
        };
        // The base attributes sit in a B_SPLINE_CURVE record (complex) or lead the subtype's.
        let (base, off) = match inst.part("B_SPLINE_CURVE") {
            Some(rec) => (Ent { inst, rec }, 0),
            None => (sub, 1),
        };
        let deg = base.int(off)?;
        let ids = base.refs(off + 1)?;
        if !(1..=64).contains(&deg) || ids.len() > 1 << 22 || ids.len() < 2 {
            return Err(base.err(format!("degree {deg} with {} control points", ids.len())));
        }
        let deg = deg as usize;
        let n = ids.len();
        let knots = match kind {
            "KNOTS" => {
                let k = if inst.complex { 0 } else { 6 };
                expand_knots(&sub, &sub.ints(k)?, &sub.reals(k + 1)?)?
            }
            k if n > deg => implied_knots(k, deg, n),
            _ => Vec::new(),
        };
        check_knots(&base, &knots, deg, n)?;
        let w = match inst.part("RATIONAL_B_SPLINE_CURVE") {
            Some(rec) => Ent { inst, rec }.reals(0)?,
            None => vec![1.0; n],
        };
        if w.len() != n {
            return Err(base.err(format!("{} weights for {n} control points", w.len())));
        }
        weights_ok(&base, &w)?;
        let mut pts = Vec::with_capacity(n);
        for (i, &w) in ids.iter().zip(&w) {
            let p = self.point(*i, base.line())?;
            pts.push([p.x * w, p.y * w, p.z * w, w]);
        }
        let rational = w.iter().any(|x| *x != w[0]);
        Ok(NurbsCurve { deg, knots, pts, rational })
    }

    /// A curve and its trimming, through TRIMMED_CURVE, SURFACE_CURVE and SEAM_CURVE.
    pub fn curve(&self, id: u64, from: usize, depth: usize) -> R<Bounded> {
        let inst = self.inst(id, from)?;
        if depth > DEPTH {
            return Err(EntityError::new(inst.line, format!("#{id}: curves nested deeper than {DEPTH} (cyclic?)")));
        }
        let first = self.any(id, from)?;
        let unbounded = |curve| Ok(Bounded { curve, range: None });
        if let Some(rec) = inst.part("LINE") {
            let e = Ent { inst, rec };
            let p = self.point(e.reference(1)?, e.line())?;
            let v = self.ent(e.reference(2)?, e.line(), "VECTOR")?;
            let d = self.direction(v.reference(1)?, v.line())? * v.real(2)?;
            return unbounded(Curve::Line { p, d });
        }
        if let Some(rec) = inst.part("CIRCLE") {
            let e = Ent { inst, rec };
            let f = self.frame(e.reference(1)?, e.line())?;
            let r = e.real(2)?;
            if !(r > 0.0 && r.is_finite()) {
                return Err(e.err(format!("radius {r}")));
            }
            return unbounded(Curve::Conic { f, a: r, b: r });
        }
        if let Some(rec) = inst.part("ELLIPSE") {
            let e = Ent { inst, rec };
            let f = self.frame(e.reference(1)?, e.line())?;
            let (a, b) = (e.real(2)?, e.real(3)?);
            if !(a > 0.0 && b > 0.0 && a.is_finite() && b.is_finite()) {
                return Err(e.err(format!("semi-axes {a}, {b}")));
            }
            return unbounded(Curve::Conic { f, a, b });
        }
        if bspline_kind(inst, "B_SPLINE_CURVE").is_some() {
            return unbounded(Curve::Nurbs(self.bspline_curve(id, from)?));
        }
        if let Some(rec) = inst.part("TRIMMED_CURVE") {
            let e = Ent { inst, rec };
            let basis = self.curve(e.reference(1)?, e.line(), depth + 1)?;
            let trim = |k: usize| -> R<Option<f64>> {
                // A trimming select: a parameter value (preferred) or a point.
                let mut par = None;
                let mut pt = None;
                for v in e.list(k)? {
                    match v {
                        Value::Typed(n, a) if n == "PARAMETER_VALUE" => {
                            par = a.first().and_then(super::entity::real_of)
                        }
                        Value::Real(x) => par = Some(*x),
                        Value::Ref(r) => pt = Some(self.point(*r, e.line())?),
                        _ => {}
                    }
                }
                let scale = if matches!(basis.curve, Curve::Conic { .. }) { self.angle } else { 1.0 };
                Ok(par.map(|x| x * scale).or_else(|| pt.map(|p| basis.curve.param_of(p))))
            };
            let (t1, t2) = (trim(2)?, trim(3)?);
            let sense = e.boolean(4)?;
            let (Some(mut a), Some(mut b)) = (t1, t2) else { return Err(e.err("a trim without a parameter or point")) };
            if let Some(p) = basis.curve.period() {
                if sense && b <= a {
                    b += p;
                } else if !sense && a <= b {
                    a += p;
                }
            }
            return Ok(Bounded { curve: basis.curve, range: Some([a, b]) });
        }
        for name in ["SURFACE_CURVE", "SEAM_CURVE", "INTERSECTION_CURVE", "BOUNDED_SURFACE_CURVE"] {
            if let Some(rec) = inst.part(name) {
                let e = Ent { inst, rec };
                return self.curve(e.reference(1)?, e.line(), depth + 1);
            }
        }
        Err(first.err("a curve type this importer does not read yet"))
    }

    /// A surface and, for the conversion, how the file's `(u, v)` map to its `(s, t)`.
    /// `uv` are the file-parameter points the face's trims reach (they size the unbounded
    /// surfaces: a plane's rectangle, a cylinder's length and angle range).
    pub fn surface(&self, id: u64, from: usize, uv: &[DVec2]) -> R<StepSurface> {
        let inst = self.inst(id, from)?;
        let first = self.any(id, from)?;
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for q in uv {
            (lo, hi) = (lo.min(*q), hi.max(*q));
        }
        if uv.is_empty() || !(lo.is_finite() && hi.is_finite()) {
            return Err(first.err("an unbounded surface with no bounds to size it"));
        }
        // The angle range of a revolution: the trims' (at most one turn).
        let angles = |lo: f64, hi: f64| {
            let hi = hi.min(lo + TAU).max(lo + 1e-9);
            [lo, hi]
        };
        let pad = |lo: f64, hi: f64| {
            let p = (hi - lo).abs().max(1e-9) * 1e-3;
            (lo - p, hi + p)
        };
        let kind = inst.type_name();
        let el = self.elementary(id, from, 0)?;
        if let Some((Elementary::Plane(f), name)) = el {
            let (u0, u1) = pad(lo.x, hi.x);
            let (v0, v1) = pad(lo.y, hi.y);
            let corner = |u: f64, v: f64| {
                let q = f.o + f.x * u + f.y * v;
                [q.x, q.y, q.z, 1.0]
            };
            let pts = vec![corner(u0, v0), corner(u1, v0), corner(u0, v1), corner(u1, v1)];
            let n = NurbsSurface {
                deg: [1, 1],
                n: [2, 2],
                knots: [vec![u0, u0, u1, u1], vec![v0, v0, v1, v1]],
                pts,
                rational: false,
            };
            return Ok(StepSurface { surface: Surface::Nurbs(n), map: StMap::default(), kind: name });
        }
        if bspline_kind(inst, "B_SPLINE_SURFACE").is_some() {
            let n = self.bspline_surface(id, from)?;
            return Ok(StepSurface { surface: Surface::Nurbs(n), map: StMap::default(), kind: "B-spline" });
        }
        // Revolutions: generatrix (a line or an arc in the frame's xz half-plane) about z.
        let line_gen = |f: &Frame, at: &dyn Fn(f64) -> DVec3| {
            let (v0, v1) = pad(lo.y, hi.y);
            let (a, b) = (at(v0), at(v1));
            let c = NurbsCurve {
                deg: 1,
                knots: vec![v0, v0, v1, v1],
                pts: vec![[a.x, a.y, a.z, 1.0], [b.x, b.y, b.z, 1.0]],
                rational: false,
            };
            Revolution {
                p: f.o,
                d: f.z,
                generatrix: Generatrix::Curve(c, glam::DAffine3::IDENTITY),
                angles: angles(lo.x, hi.x),
            }
        };
        let arc_gen = |f: &Frame, centre: f64, r: f64, v: [f64; 2]| -> (Revolution, ArcKnots) {
            let arcs = ArcKnots::new(v[0], v[1]);
            let c = arcs.circle(f.o + f.x * centre, f.x * r, f.z * r);
            let rev = Revolution {
                p: f.o,
                d: f.z,
                generatrix: Generatrix::Curve(c, glam::DAffine3::IDENTITY),
                angles: angles(lo.x, hi.x),
            };
            (rev, arcs)
        };
        match el {
            Some((Elementary::Cylinder(f, r), name)) => {
                let rev = line_gen(&f, &|v| f.o + f.x * r + f.z * v);
                return Ok(StepSurface { surface: Surface::Revolution(rev), map: StMap::swapped(), kind: name });
            }
            Some((Elementary::Cone(f, r, alpha), name)) => {
                let tan = alpha.tan();
                let rev = line_gen(&f, &|v| f.o + f.x * (r + v * tan) + f.z * v);
                return Ok(StepSurface { surface: Surface::Revolution(rev), map: StMap::swapped(), kind: name });
            }
            Some((Elementary::Sphere(f, r), name)) => {
                let (v0, v1) = pad(lo.y.max(-FRAC_PI_2), hi.y.min(FRAC_PI_2));
                let (rev, arcs) = arc_gen(&f, 0.0, r, [v0.max(-FRAC_PI_2), v1.min(FRAC_PI_2)]);
                let surface = AngleS::surface(Surface::Revolution(rev), arcs);
                return Ok(StepSurface { surface, map: StMap::swapped(), kind: name });
            }
            Some((Elementary::Torus(f, big, small), name)) => {
                let (v0, v1) = pad(lo.y, hi.y);
                let (rev, arcs) = arc_gen(&f, big, small, [v0, v1.min(v0 + TAU)]);
                let surface = AngleS::surface(Surface::Revolution(rev), arcs);
                return Ok(StepSurface { surface, map: StMap::swapped(), kind: name });
            }
            _ => {}
        }
        if let Some(rec) = inst.part("SURFACE_OF_REVOLUTION") {
            let e = Ent { inst, rec };
            let b = self.curve(e.reference(1)?, e.line(), 0)?;
            let (p, d) = self.axis1(e.reference(2)?, e.line())?;
            let (v0, v1) = pad(lo.y, hi.y);
            let (c, arcs) = self.as_nurbs(&b.curve, [v0, v1], &e)?;
            let rev = Revolution {
                p,
                d,
                generatrix: Generatrix::Curve(c, glam::DAffine3::IDENTITY),
                angles: angles(lo.x, hi.x),
            };
            let surface = Surface::Revolution(rev);
            let surface = match arcs {
                Some(a) => AngleS::surface(surface, a),
                None => surface,
            };
            return Ok(StepSurface { surface, map: StMap::swapped(), kind: "revolution" });
        }
        if let Some(rec) = inst.part("SURFACE_OF_LINEAR_EXTRUSION") {
            let e = Ent { inst, rec };
            let b = self.curve(e.reference(1)?, e.line(), 0)?;
            let v = self.ent(e.reference(2)?, e.line(), "VECTOR")?;
            let d = self.direction(v.reference(1)?, v.line())? * v.real(2)?;
            let (u0, u1) = pad(lo.x, hi.x);
            let (v0, v1) = pad(lo.y, hi.y);
            let (c, arcs) = self.as_nurbs(&b.curve, [u0, u1], &e)?;
            let row = |t: f64| -> Vec<H> {
                c.pts
                    .iter()
                    .map(|h| [h[0] + d.x * t * h[3], h[1] + d.y * t * h[3], h[2] + d.z * t * h[3], h[3]])
                    .collect()
            };
            let n = NurbsSurface {
                deg: [c.deg, 1],
                n: [c.pts.len(), 2],
                knots: [c.knots.clone(), vec![v0, v0, v1, v1]],
                pts: [row(v0), row(v1)].concat(),
                rational: c.rational,
            };
            let surface = match arcs {
                Some(a) => AngleS::surface(Surface::Nurbs(n), a),
                None => Surface::Nurbs(n),
            };
            return Ok(StepSurface { surface, map: StMap::default(), kind: "extrusion" });
        }
        Err(first.err(format!("a surface type ({kind}) this importer does not read yet")))
    }

    /// A swept curve as a NURBS over (at least) `range` of its parameter: lines and B-splines
    /// as they are; conics as rational quadratic arcs whose knots are the angles (with the
    /// angle-to-parameter map).
    fn as_nurbs(&self, c: &Curve, range: [f64; 2], e: &Ent) -> R<(NurbsCurve, Option<ArcKnots>)> {
        match c {
            Curve::Nurbs(n) => Ok((n.clone(), None)),
            Curve::Line { p, d } => {
                let (a, b) = (*p + *d * range[0], *p + *d * range[1]);
                let n = NurbsCurve {
                    deg: 1,
                    knots: vec![range[0], range[0], range[1], range[1]],
                    pts: vec![[a.x, a.y, a.z, 1.0], [b.x, b.y, b.z, 1.0]],
                    rational: false,
                };
                Ok((n, None))
            }
            Curve::Conic { f, a, b } => {
                if range[1] - range[0] > TAU + 1e-6 {
                    return Err(e.err("a swept conic over more than one turn"));
                }
                let arcs = ArcKnots::new(range[0], range[1]);
                Ok((arcs.circle(f.o, f.x * *a, f.y * *b), Some(arcs)))
            }
        }
    }

    fn bspline_surface(&self, id: u64, from: usize) -> R<NurbsSurface> {
        let inst = self.inst(id, from)?;
        let Some((kind, sub)) = bspline_kind(inst, "B_SPLINE_SURFACE") else {
            return Err(EntityError::new(inst.line, format!("#{id} {} is not a B-spline surface", inst.type_name())));
        };
        let (base, off) = match inst.part("B_SPLINE_SURFACE") {
            Some(rec) => (Ent { inst, rec }, 0),
            None => (sub, 1),
        };
        let (du, dv) = (base.int(off)?, base.int(off + 1)?);
        let rows = base.list(off + 2)?;
        if !(1..=64).contains(&du) || !(1..=64).contains(&dv) {
            return Err(base.err(format!("degrees {du} x {dv}")));
        }
        let (du, dv) = (du as usize, dv as usize);
        let nu = rows.len();
        let nv = match rows.first() {
            Some(Value::List(r)) => r.len(),
            _ => 0,
        };
        if nu < 2 || nv < 2 || nu * nv > 1 << 24 {
            return Err(base.err(format!("{nu} x {nv} control points")));
        }
        let grid = |v: &[Value], what: &str| -> R<Vec<Vec<Value>>> {
            let mut out = Vec::with_capacity(nu);
            for r in v {
                match r {
                    Value::List(r) if r.len() == nv => out.push(r.clone()),
                    _ => return Err(base.err(format!("the {what} are not a {nu} x {nv} grid"))),
                }
            }
            Ok(out)
        };
        let ids = grid(rows, "control points")?;
        let (ku, kv) = match kind {
            "KNOTS" => {
                let k = if inst.complex { 0 } else { 8 };
                let um = expand_knots(&sub, &sub.ints(k)?, &sub.reals(k + 2)?)?;
                let vm = expand_knots(&sub, &sub.ints(k + 1)?, &sub.reals(k + 3)?)?;
                (um, vm)
            }
            k => (implied_knots(k, du, nu), implied_knots(k, dv, nv)),
        };
        check_knots(&base, &ku, du, nu)?;
        check_knots(&base, &kv, dv, nv)?;
        let w: Option<Vec<Vec<Value>>> = match inst.part("RATIONAL_B_SPLINE_SURFACE") {
            Some(rec) => Some(grid(Ent { inst, rec }.list(0)?, "weights")?),
            None => None,
        };
        let mut pts = vec![[0.0; 4]; nu * nv];
        let mut first_w = None;
        let mut rational = false;
        for i in 0..nu {
            for j in 0..nv {
                let Value::Ref(r) = ids[i][j] else { return Err(base.err("a control point that is not a reference")) };
                let p = self.point(r, base.line())?;
                let wt = match &w {
                    Some(w) => {
                        super::entity::real_of(&w[i][j]).ok_or_else(|| base.err("a weight that is not a number"))?
                    }
                    None => 1.0,
                };
                weights_ok(&base, &[wt])?;
                rational |= *first_w.get_or_insert(wt) != wt;
                pts[i + nu * j] = [p.x * wt, p.y * wt, p.z * wt, wt];
            }
        }
        Ok(NurbsSurface { deg: [du, dv], n: [nu, nv], knots: [ku, kv], pts, rational })
    }
}

/// An ISO 10303-42 elementary surface: its placement and sizes (a cone's semi-angle in
/// radians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Elementary {
    Plane(Frame),
    Cylinder(Frame, f64),
    Cone(Frame, f64, f64),
    Sphere(Frame, f64),
    Torus(Frame, f64, f64),
}

impl Elementary {
    /// The surface moved by `d` along its unit normal `S_u x S_v` (ISO 10303-42
    /// offset_surface), which is again elementary: the plane moved along its axis, the
    /// cylinder's, sphere's and torus's (tube) radius grown by `d`, the cone's radius by
    /// `d cos(alpha)` with its apex moved `-d sin(alpha)` along the axis, so that each keeps
    /// the basis surface's `(u, v)`. `None` where the offset passes the axis or centre.
    pub fn offset(&self, d: f64) -> Option<Self> {
        let grown = |r: f64| (r + d > 0.0).then_some(r + d);
        Some(match *self {
            Elementary::Plane(f) => Elementary::Plane(Frame { o: f.o + f.z * d, ..f }),
            Elementary::Cylinder(f, r) => Elementary::Cylinder(f, grown(r)?),
            Elementary::Sphere(f, r) => Elementary::Sphere(f, grown(r)?),
            Elementary::Torus(f, big, small) => Elementary::Torus(f, big, grown(small)?),
            Elementary::Cone(f, r, a) => {
                let r = r + d * a.cos();
                (r >= 0.0).then_some(())?;
                Elementary::Cone(Frame { o: f.o - f.z * (d * a.sin()), ..f }, r, a)
            }
        })
    }
}

impl Model<'_> {
    /// Instance `id` as an elementary surface (also offset, through OFFSET_SURFACE, any
    /// depth up to 8), with its kind for the report; `None` for other surfaces. An offset of
    /// another surface (a B-spline's offset is not rational) is an error of its own type,
    /// counted per type by the reader.
    pub fn elementary(&self, id: u64, from: usize, depth: usize) -> R<Option<(Elementary, &'static str)>> {
        let inst = self.inst(id, from)?;
        let framed = |name: &str| -> R<Option<(Ent, Frame)>> {
            match inst.part(name) {
                Some(rec) => {
                    let e = Ent { inst, rec };
                    let f = self.frame(e.reference(1)?, e.line())?;
                    Ok(Some((e, f)))
                }
                None => Ok(None),
            }
        };
        if let Some((_, f)) = framed("PLANE")? {
            return Ok(Some((Elementary::Plane(f), "plane")));
        }
        if let Some((e, f)) = framed("CYLINDRICAL_SURFACE")? {
            return Ok(Some((Elementary::Cylinder(f, positive(&e, 2)?), "cylinder")));
        }
        if let Some((e, f)) = framed("CONICAL_SURFACE")? {
            let (r, a) = (e.real(2)?, e.real(3)? * self.angle);
            if !(r >= 0.0 && a.tan().is_finite() && a.abs() < FRAC_PI_2) {
                return Err(e.err("a negative radius or a bad semi-angle"));
            }
            return Ok(Some((Elementary::Cone(f, r, a), "cone")));
        }
        if let Some((e, f)) = framed("SPHERICAL_SURFACE")? {
            return Ok(Some((Elementary::Sphere(f, positive(&e, 2)?), "sphere")));
        }
        for name in ["TOROIDAL_SURFACE", "DEGENERATE_TOROIDAL_SURFACE"] {
            if let Some((e, f)) = framed(name)? {
                let big = e.real(2)?;
                if !big.is_finite() {
                    return Err(e.err(format!("major radius {big}")));
                }
                return Ok(Some((Elementary::Torus(f, big, positive(&e, 3)?), "torus")));
            }
        }
        if let Some(rec) = inst.part("OFFSET_SURFACE") {
            let e = Ent { inst, rec };
            if depth > 8 {
                return Err(e.err("offsets nested deeper than 8 (cyclic?)"));
            }
            let (basis, d) = (e.reference(1)?, e.real(2)?);
            if !(d.is_finite() && d.abs() <= 1e15) {
                return Err(e.err(format!("offset distance {d}")));
            }
            let Some((el, _)) = self.elementary(basis, e.line(), depth + 1)? else {
                let b = self.inst(basis, e.line())?;
                let of = match bspline_kind(b, "B_SPLINE_SURFACE") {
                    Some(_) => "B_SPLINE_SURFACE".to_string(),
                    None => b.records.first().map_or_else(String::new, |r| r.name.clone()),
                };
                return Err(e.err(format!(
                    "a surface type (OFFSET_SURFACE of {of}) this importer does not read yet: only offsets of \
                     planes, cylinders, cones, spheres and tori are exact surfaces of their own kind"
                )));
            };
            let name = match el {
                Elementary::Plane(_) => "offset plane",
                Elementary::Cylinder(..) => "offset cylinder",
                Elementary::Cone(..) => "offset cone",
                Elementary::Sphere(..) => "offset sphere",
                Elementary::Torus(..) => "offset torus",
            };
            return match el.offset(d) {
                Some(o) => Ok(Some((o, name))),
                None => Err(e.err(format!("an offset of {d} passes the basis surface's axis or centre"))),
            };
        }
        Ok(None)
    }
}

fn positive(e: &Ent, k: usize) -> R<f64> {
    let r = e.real(k)?;
    if r > 0.0 && r.is_finite() { Ok(r) } else { Err(e.err(format!("argument {} is {r}, not a positive size", k + 1))) }
}

/// A surface ready for conversion.
#[derive(Clone, Debug)]
pub struct StepSurface {
    pub surface: Surface,
    pub map: StMap,
    /// `plane`, `cylinder`, `B-spline`, ... for the report.
    pub kind: &'static str,
}

/// How the file's `(u, v)` become the surface's `(s, t)`: a swap for revolutions (the file's
/// `u` is the angle), else as they are. Where a direction is a circle's arc the surface takes
/// the angle itself ([`AngleS`]), so every map is exact and trim curves map unchanged.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StMap {
    /// `(s, t) = (v, u)`.
    pub swap: bool,
}

impl StMap {
    fn swapped() -> Self {
        Self { swap: true }
    }

    pub fn apply(&self, uv: DVec2) -> DVec2 {
        if self.swap { DVec2::new(uv.y, uv.x) } else { uv }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_knots_trace_the_circle_at_the_angle() {
        let a = ArcKnots::new(-0.3, 4.0);
        let c = a.circle(DVec3::ZERO, DVec3::X * 2.0, DVec3::Y * 2.0);
        for k in 0..=20 {
            let t = -0.3 + 4.3 * k as f64 / 20.0;
            let want = DVec3::new(2.0 * t.cos(), 2.0 * t.sin(), 0.0);
            let got = c.eval3(a.param(t));
            assert!((got - want).length() < 1e-13, "{t}: {got} {want}");
        }
    }
}

#[cfg(test)]
mod map_tests {
    use super::*;
    use crate::step::part21;

    /// Each analytic surface (and its offsets), at the file's `(u, v)` mapped by its
    /// [`StMap`], is the surface ISO 10303-42 defines there (so trims in the file's
    /// parameters land where they should).
    #[test]
    fn analytic_surfaces_at_the_files_parameters() {
        let text = "ISO-10303-21;\nDATA;\n#1=CARTESIAN_POINT('',(1.,2.,3.));\n#2=DIRECTION('',(0.,0.6,0.8));\n\
            #3=DIRECTION('',(1.,0.,0.));\n#4=AXIS2_PLACEMENT_3D('',#1,#2,#3);\n#5=CYLINDRICAL_SURFACE('',#4,2.);\n\
            #6=CONICAL_SURFACE('',#4,2.,0.3);\n#7=SPHERICAL_SURFACE('',#4,2.);\n#8=TOROIDAL_SURFACE('',#4,5.,2.);\n\
            #9=PLANE('',#4);\n#10=OFFSET_SURFACE('',#5,0.5,.F.);\n#11=OFFSET_SURFACE('',#6,0.5,.F.);\n\
            #12=OFFSET_SURFACE('',#7,-0.5,.F.);\n#13=OFFSET_SURFACE('',#8,0.5,.F.);\n#14=OFFSET_SURFACE('',#9,0.7,.F.);\n\
            #15=OFFSET_SURFACE('',#13,-1.,.F.);\nENDSEC;\nEND-ISO-10303-21;\n";
        let x = part21::parse(text.as_bytes()).expect("parses");
        let m = Model { x: &x, angle: 1.0 };
        let f = m.frame(4, 1).expect("frame");
        let (o, ex, ey, ez) = (f.o, f.x, f.y, f.z);
        type Want = fn(DVec3, DVec3, DVec3, DVec3, f64, f64) -> DVec3;
        let cases: [(u64, Want); 11] = [
            (5, |o, x, y, z, u, v| o + (x * u.cos() + y * u.sin()) * 2.0 + z * v),
            (6, |o, x, y, z, u, v| o + (x * u.cos() + y * u.sin()) * (2.0 + v * 0.3f64.tan()) + z * v),
            (7, |o, x, y, z, u, v| o + (x * u.cos() + y * u.sin()) * (2.0 * v.cos()) + z * (2.0 * v.sin())),
            (8, |o, x, y, z, u, v| o + (x * u.cos() + y * u.sin()) * (5.0 + 2.0 * v.cos()) + z * (2.0 * v.sin())),
            (9, |o, x, y, _, u, v| o + x * u + y * v),
            // Offsets: the basis point plus the distance along the unit normal S_u x S_v
            // (ISO 10303-42), at the basis surface's (u, v).
            (10, |o, x, y, z, u, v| o + (x * u.cos() + y * u.sin()) * 2.5 + z * v),
            (11, |o, x, y, z, u, v| {
                let (er, a) = (x * u.cos() + y * u.sin(), 0.3f64);
                o + er * (2.0 + v * a.tan()) + z * v + (er * a.cos() - z * a.sin()) * 0.5
            }),
            (12, |o, x, y, z, u, v| o + (x * u.cos() + y * u.sin()) * (1.5 * v.cos()) + z * (1.5 * v.sin())),
            (13, |o, x, y, z, u, v| o + (x * u.cos() + y * u.sin()) * (5.0 + 2.5 * v.cos()) + z * (2.5 * v.sin())),
            (14, |o, x, y, z, u, v| o + x * u + y * v + z * 0.7),
            (15, |o, x, y, z, u, v| o + (x * u.cos() + y * u.sin()) * (5.0 + 1.5 * v.cos()) + z * (1.5 * v.sin())),
        ];
        let uv = [DVec2::new(-0.5, -1.2), DVec2::new(4.0, 1.3)];
        for (id, want) in cases {
            let s = m.surface(id, 1, &uv).expect("surface");
            let mut out = Vec::new();
            let mut stats = crate::iges::convert::ConvertStats::default();
            s.surface.to_patches(crate::iges::Conversion::Exact, 1e-6, &mut out, &mut stats).expect("patches");
            for k in 0..=10 {
                for j in 0..=10 {
                    let q = DVec2::new(-0.5 + 4.5 * k as f64 / 10.0, -1.2 + 2.5 * j as f64 / 10.0);
                    let st = s.map.apply(q);
                    let got = s.surface.eval(st.x, st.y);
                    let w = want(o, ex, ey, ez, q.x, q.y);
                    assert!((got - w).length() < 1e-12, "#{id} {}: at {q} {got} != {w}", s.kind);
                    // And the exact patches cover it there.
                    let c = out
                        .iter()
                        .find(|c| {
                            st.x >= c.s[0] - 1e-12
                                && st.x <= c.s[1] + 1e-12
                                && st.y >= c.t[0] - 1e-12
                                && st.y <= c.t[1] + 1e-12
                        })
                        .expect("a patch covers the point");
                    let local = renderer::trim::PatchTrim { patch: 0, surface: 0, s: c.s, t: c.t, angular: c.angular }
                        .unmap(st);
                    let p = c.patch.eval(local.x, local.y);
                    assert!((p - w).length() < 1e-11, "#{id} {}: patch at {q}: {p} != {w}", s.kind);
                }
            }
        }
        // An offset through the axis is an error naming the instance; an offset of a surface
        // that is not elementary is a type the reader counts as unsupported.
        let text = "ISO-10303-21;\nDATA;\n#1=CARTESIAN_POINT('',(0.,0.,0.));\n#2=DIRECTION('',(0.,0.,1.));\n\
            #3=DIRECTION('',(1.,0.,0.));\n#4=AXIS2_PLACEMENT_3D('',#1,#2,#3);\n#5=SPHERICAL_SURFACE('',#4,2.);\n\
            #6=OFFSET_SURFACE('',#5,-3.,.F.);\n#7=OFFSET_SURFACE('',#8,1.,.F.);\n\
            #8=SURFACE_OF_LINEAR_EXTRUSION('',#9,#10);\nENDSEC;\nEND-ISO-10303-21;\n";
        let x = part21::parse(text.as_bytes()).expect("parses");
        let m = Model { x: &x, angle: 1.0 };
        let e = m.elementary(6, 1, 0).err().map(|e| e.message).unwrap_or_default();
        assert!(e.starts_with("#6 OFFSET_SURFACE") && e.contains("passes"), "{e}");
        let e = m.elementary(7, 1, 0).err().map(|e| e.message).unwrap_or_default();
        assert!(e.contains("(OFFSET_SURFACE of SURFACE_OF_LINEAR_EXTRUSION) this importer does not read yet"), "{e}");
    }
}
