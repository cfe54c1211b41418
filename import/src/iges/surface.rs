//! The surfaces a 144 (or a bare entity) can draw: a 128 B-spline surface, or a 120 surface of
//! revolution of a 110 line (cones, cylinders, annuli) or of a 126 B-spline curve,
//! parameterized as IGES says, `(u, theta)` with `u` along the generatrix's own parameter
//! and `theta` the angle in radians, so that 144 trims apply unchanged.

use std::f64::consts::FRAC_PI_2;

use glam::{DAffine3, DVec2, DVec3};

use super::convert::{Conversion, ConvertStats, Converted, elevate, fit, piece_to_patches};
use super::curve::{model_curve, model_curve_points};
use super::model::{Entry, Model};
use super::nurbs::{H, NurbsCurve, NurbsSurface, SurfacePiece, project};
use super::params::{EntityError, R};
use super::spline::SplineSurface;
use renderer::geometry::rational_patch::RationalPatch;

/// The curve a 120 rotates: a 110 line `a + u (b - a)`, `u` in `[0, 1]`, or a 126 B-spline
/// over its knot domain (transformed by its own 124).
#[derive(Clone, Debug)]
pub enum Generatrix {
    Line(DVec3, DVec3),
    Curve(NurbsCurve, DAffine3),
}

impl Generatrix {
    fn eval(&self, u: f64) -> DVec3 {
        match self {
            Self::Line(a, b) => *a + (*b - *a) * u,
            Self::Curve(c, xf) => xf.transform_point3(c.eval3(u)),
        }
    }

    fn domain(&self) -> [f64; 2] {
        match self {
            Self::Line(..) => [0.0, 1.0],
            Self::Curve(c, _) => c.domain(),
        }
    }

    /// The generatrix's exact rational Bézier pieces in model space: homogeneous control
    /// points (`w x, w y, w z, w`) and the parameter range each covers.
    fn pieces(&self) -> Vec<(Vec<glam::DVec4>, [f64; 2])> {
        match self {
            Self::Line(a, b) => vec![(vec![a.extend(1.0), b.extend(1.0)], [0.0, 1.0])],
            Self::Curve(c, xf) => c
                .bezier_pieces()
                .into_iter()
                .map(|piece| {
                    let h = piece.pts.iter().map(|h| (xf.transform_point3(project(*h)) * h[3]).extend(h[3])).collect();
                    (h, piece.span)
                })
                .collect(),
        }
    }

    /// The generatrix's Bézier span breaks.
    fn breaks(&self) -> Vec<f64> {
        match self {
            Self::Line(..) => vec![0.0, 1.0],
            Self::Curve(c, _) => {
                let mut k: Vec<f64> = c.knots[c.deg..=c.pts.len()].to_vec();
                k.dedup();
                k
            }
        }
    }
}

/// A 120: `S(u, theta)` is the generatrix point at `u` rotated by `theta` about the axis line
/// through `p` with unit direction `d`.
#[derive(Clone, Debug)]
pub struct Revolution {
    pub p: DVec3,
    pub d: DVec3,
    pub generatrix: Generatrix,
    pub angles: [f64; 2],
}

impl Revolution {
    /// The surface as exact rational patches: each generatrix piece (degree `p`) swept along
    /// arcs of at most 90 degrees, rational quadratics with middle weight `cos(half angle)`
    /// whose middle control points lie at `1 / cos(half angle)` of the radius (Piegl & Tiller
    /// 8.5). `v` runs along the arc, not in proportion to the angle: the patches' trims map
    /// it by [`renderer::trim::arc_angle`].
    fn exact_patches(&self, out: &mut Vec<Converted>, stats: &mut ConvertStats) -> Result<usize, String> {
        let [t0, t1] = self.angles;
        let n = ((t1 - t0) / std::f64::consts::FRAC_PI_2 - 1e-9).ceil().max(1.0) as usize;
        let pieces = self.generatrix.pieces();
        for k in 0..n {
            let (a0, a1) = (t0 + (t1 - t0) * k as f64 / n as f64, t0 + (t1 - t0) * (k + 1) as f64 / n as f64);
            let h = 0.5 * (a1 - a0);
            for (g, span) in &pieces {
                let mut cp = Vec::with_capacity(3 * g.len());
                for (angle, scale, weight) in [(a0, 1.0, 1.0), (a0 + h, 1.0 / h.cos(), h.cos()), (a1, 1.0, 1.0)] {
                    for q in g {
                        let p = q.truncate() / q.w;
                        let axis = self.p + self.d * self.d.dot(p - self.p);
                        let r = (p - axis) * scale;
                        let (sin, cos) = angle.sin_cos();
                        let x = axis + r * cos + self.d.cross(r) * sin;
                        let w = q.w * weight;
                        cp.push((x * w).extend(w));
                    }
                }
                let patch = RationalPatch::new([g.len() - 1, 2], cp).map_err(|e| e.to_string())?;
                out.push(Converted { patch: patch.into(), s: *span, t: [a0, a1], angular: [false, true] });
                stats.exact_pieces += 1;
            }
        }
        Ok(n * pieces.len())
    }

    pub fn eval(&self, u: f64, theta: f64) -> DVec3 {
        let v = self.generatrix.eval(u) - self.p;
        let (s, c) = theta.sin_cos();
        self.p + v * c + self.d.cross(v) * s + self.d * (self.d.dot(v) * (1.0 - c))
    }
}

/// An angle range split into arcs of at most 90 degrees, whose knots are the angles: the
/// rational quadratic NURBS of a circle over it, and the map from an angle to its parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ArcKnots {
    pub breaks: Vec<f64>,
}

impl ArcKnots {
    pub fn new(a0: f64, a1: f64) -> Self {
        let n = ((a1 - a0) / FRAC_PI_2 - 1e-9).ceil().max(1.0) as usize;
        Self { breaks: (0..=n).map(|k| a0 + (a1 - a0) * k as f64 / n as f64).collect() }
    }

    /// `c + cos(t) x + sin(t) y` over the range as an exact rational quadratic NURBS.
    pub fn circle(&self, c: DVec3, x: DVec3, y: DVec3) -> NurbsCurve {
        let mut pts: Vec<H> = Vec::new();
        let mut knots = vec![self.breaks[0]; 3];
        for w in self.breaks.windows(2) {
            let (a0, a1) = (w[0], w[1]);
            let h = 0.5 * (a1 - a0);
            let at = |t: f64, s: f64| c + (x * t.cos() + y * t.sin()) * s;
            if pts.is_empty() {
                let p = at(a0, 1.0);
                pts.push([p.x, p.y, p.z, 1.0]);
            }
            let (m, e) = (at(a0 + h, 1.0 / h.cos()), at(a1, 1.0));
            let wm = h.cos();
            pts.push([m.x * wm, m.y * wm, m.z * wm, wm]);
            pts.push([e.x, e.y, e.z, 1.0]);
            knots.extend([a1, a1]);
        }
        knots.push(*self.breaks.last().unwrap_or(&0.0));
        NurbsCurve { deg: 2, knots, pts, rational: true }
    }

    /// The NURBS parameter of an angle.
    pub fn param(&self, angle: f64) -> f64 {
        let n = self.breaks.len() - 1;
        let k = self.breaks.partition_point(|&b| b <= angle).clamp(1, n) - 1;
        let (a0, a1) = (self.breaks[k], self.breaks[k + 1]);
        a0 + (a1 - a0) * renderer::trim::arc_param(a0, a1 - a0, angle)
    }
}

/// A surface whose `s` is an angle where `inner`'s is the parameter of a circle's exact
/// rational quadratic arcs with knots at the angles `arcs.breaks` (a sphere's or torus's
/// meridian, an extruded circle: ISO 10303-42 parameterizes them by the angle):
/// `S(angle, t) = inner(arcs.param(angle), t)`. Its exact patches are `inner`'s, each
/// spanning one arc, with `s` marked angular ([`renderer::trim::arc_angle`] maps `u` to the
/// angle exactly), so trims in the angle need no fitting.
#[derive(Clone, Debug)]
pub struct AngleS {
    pub inner: Box<Surface>,
    pub arcs: ArcKnots,
}

impl AngleS {
    /// `inner` with its `s` taken as the angle.
    pub fn surface(inner: Surface, arcs: ArcKnots) -> Surface {
        Surface::AngleS(Self { inner: Box::new(inner), arcs })
    }

    fn exact_patches(&self, tol: f64, out: &mut Vec<Converted>, stats: &mut ConvertStats) -> Result<usize, String> {
        let first = out.len();
        let n = self.inner.to_patches(Conversion::Exact, tol, out, stats)?;
        for c in &mut out[first..] {
            // Each exact piece spans one arc (knot insertion at the arcs' double knots).
            c.angular[0] = true;
        }
        Ok(n)
    }
}

/// A 118 ruled surface `S(u, v) = (1 - v) C1(t1(u)) + v C2(t2(u))`, `u, v in [0, 1]`: form 1
/// joins equal relative parameter values, form 0 equal relative arc lengths (IGES 5.3, 4.16).
#[derive(Clone, Debug)]
pub struct Ruled {
    pub curves: [(NurbsCurve, DAffine3); 2],
    /// DIRFLG = 1: the second curve runs backwards.
    pub reversed: bool,
    /// Form 0: per curve, the cumulative arc length at 512 equal parameter steps (normalized).
    pub arc_tables: Option<[Vec<f64>; 2]>,
}

const ARC_STEPS: usize = 512;

fn arc_table(c: &(NurbsCurve, DAffine3)) -> Vec<f64> {
    let [a, b] = c.0.domain();
    let p = |k: usize| c.1.transform_point3(c.0.eval3(a + (b - a) * k as f64 / ARC_STEPS as f64));
    let mut t = vec![0.0];
    for k in 1..=ARC_STEPS {
        let last = t[k - 1];
        t.push(last + (p(k) - p(k - 1)).length());
    }
    let total = t[ARC_STEPS].max(1e-300);
    t.iter_mut().for_each(|x| *x /= total);
    t
}

impl Ruled {
    /// The parameter of curve `k` at relative position `u`.
    fn param(&self, k: usize, u: f64) -> f64 {
        let [a, b] = self.curves[k].0.domain();
        let u = if k == 1 && self.reversed { 1.0 - u } else { u };
        let x = match &self.arc_tables {
            None => u,
            Some(tables) => {
                let t = &tables[k];
                let i = t.partition_point(|&l| l <= u).clamp(1, ARC_STEPS);
                let f = ((u - t[i - 1]) / (t[i] - t[i - 1]).max(1e-300)).clamp(0.0, 1.0);
                (i - 1) as f64 / ARC_STEPS as f64 + f / ARC_STEPS as f64
            }
        };
        a + (b - a) * x
    }

    pub fn eval(&self, u: f64, v: f64) -> DVec3 {
        let at = |k: usize| {
            let (c, xf) = &self.curves[k];
            xf.transform_point3(c.eval3(self.param(k, u)))
        };
        at(0) * (1.0 - v) + at(1) * v
    }

    /// Curve `k` as homogeneous Bézier pieces (model space) over the relative positions
    /// `[u0, u1]` they cover, in increasing `u` (the second curve reversed under DIRFLG).
    fn relative_pieces(&self, k: usize) -> Vec<(Vec<glam::DVec4>, [f64; 2])> {
        let (c, xf) = &self.curves[k];
        let [lo, hi] = c.domain();
        let rel = |x: f64| (x - lo) / (hi - lo);
        let mut out: Vec<(Vec<glam::DVec4>, [f64; 2])> = c
            .bezier_pieces()
            .into_iter()
            .map(|p| {
                let h = p.pts.iter().map(|h| (xf.transform_point3(project(*h)) * h[3]).extend(h[3])).collect();
                (h, [rel(p.span[0]), rel(p.span[1])])
            })
            .collect();
        if k == 1 && self.reversed {
            out.reverse();
            for (h, r) in out.iter_mut() {
                h.reverse();
                *r = [1.0 - r[1], 1.0 - r[0]];
            }
        }
        out
    }

    /// Form 1 as exact patches: both curves split at the union of their span breaks and
    /// raised to one degree `p`; with `A = (X_a, w_a)` and `B = (X_b, w_b)` over a span,
    /// `S = ((1 - v) X_a w_b + v X_b w_a) / (w_a w_b)`, rational of degree `(2p, 1)` (degree
    /// `(p, 1)` where both are polynomial).
    fn exact_patches(&self, out: &mut Vec<Converted>, stats: &mut ConvertStats) -> Result<usize, String> {
        let pieces = [self.relative_pieces(0), self.relative_pieces(1)];
        if pieces.iter().any(|p| p.is_empty()) {
            return Err("a curve of the ruled surface has no span".into());
        }
        let breaks = self.breaks();
        let (p, rational) = self.exact_degree();
        // Curve k over the relative range [a, b] (inside one of its pieces) at degree p.
        let part = |k: usize, a: f64, b: f64| -> Vec<glam::DVec4> {
            let (h, r) = pieces[k]
                .iter()
                .find(|(_, r)| a >= r[0] - 1e-12 && b <= r[1] + 1e-12)
                .or_else(|| pieces[k].last())
                .expect("a curve has pieces");
            let w = (r[1] - r[0]).max(f64::MIN_POSITIVE);
            let (a, b) = (((a - r[0]) / w).clamp(0.0, 1.0), ((b - r[0]) / w).clamp(0.0, 1.0));
            let right = if a > 0.0 { renderer::trim::split_homogeneous(h, a).1 } else { h.clone() };
            let mut q = if b < 1.0 { renderer::trim::split_homogeneous(&right, (b - a) / (1.0 - a)).0 } else { right };
            while q.len() < p + 1 {
                q = elevate(&q);
            }
            q
        };
        for span in breaks.windows(2) {
            let (a, b) = (part(0, span[0], span[1]), part(1, span[0], span[1]));
            let (deg, cp) = if rational {
                // Bernstein products of degree p x p: X_a w_b and X_b w_a over w_a w_b.
                let bin = renderer::geometry::rational_patch::binomials();
                let mut rows = vec![glam::DVec4::ZERO; 2 * (2 * p + 1)];
                for i in 0..=p {
                    for j in 0..=p {
                        let f = bin[p][i] * bin[p][j] / bin[2 * p][i + j];
                        let w = a[i].w * b[j].w;
                        rows[i + j] += (a[i].truncate() * b[j].w).extend(w) * f;
                        rows[2 * p + 1 + i + j] += (b[i].truncate() * a[j].w).extend(a[j].w * b[i].w) * f;
                    }
                }
                ([2 * p, 1], rows)
            } else {
                let unit = |q: &glam::DVec4| (q.truncate() / q.w).extend(1.0);
                ([p, 1], a.iter().chain(&b).map(unit).collect())
            };
            let patch = RationalPatch::new(deg, cp).map_err(|e| e.to_string())?;
            out.push(Converted { patch: patch.into(), s: [span[0], span[1]], t: [0.0, 1.0], angular: [false; 2] });
            stats.exact_pieces += 1;
        }
        Ok(breaks.len() - 1)
    }

    /// The curves' common degree `p` and whether either is rational: the exact patches are of
    /// degree `(p, 1)`, or `(2 p, 1)` when rational.
    fn exact_degree(&self) -> (usize, bool) {
        let p = self.curves.iter().map(|(c, _)| c.deg).max().unwrap_or(1);
        (p, self.curves.iter().any(|(c, _)| c.rational))
    }

    /// Both curves' Bézier span breaks as relative positions (form 1), or 8 equal spans.
    fn breaks(&self) -> Vec<f64> {
        if self.arc_tables.is_some() {
            return (0..=8).map(|k| k as f64 / 8.0).collect();
        }
        let mut b: Vec<f64> = Vec::new();
        for (k, (c, _)) in self.curves.iter().enumerate() {
            let [lo, hi] = c.domain();
            for &x in &c.knots[c.deg..=c.pts.len()] {
                let r = (x - lo) / (hi - lo);
                b.push(if k == 1 && self.reversed { 1.0 - r } else { r });
            }
        }
        b.sort_by(f64::total_cmp);
        b.dedup_by(|x, y| (*x - *y).abs() < 1e-12);
        b
    }
}

#[derive(Clone, Debug)]
pub enum Surface {
    Nurbs(NurbsSurface),
    Revolution(Revolution),
    Spline(SplineSurface),
    Ruled(Ruled),
    AngleS(AngleS),
}

/// A 108 plane `A x + B y + C z = D` as the exact bilinear NURBS `o + s e1 + t e2` (`o` the
/// plane's point nearest the origin, `e1`, `e2` orthonormal in it) over the rectangle that
/// holds `extent` (the bounding curve's points, or a 144's trim curves), padded by 1%.
pub fn plane(p: &super::params::Params, extent: &[DVec3]) -> R<NurbsSurface> {
    let n = DVec3::new(p.real(1)?, p.real(2)?, p.real(3)?);
    let d = p.real(4)?;
    let len = n.length();
    if !len.is_normal() || extent.is_empty() {
        let why = if extent.is_empty() {
            "has no bounding curve and no trim curves to give its extent"
        } else {
            "has a zero normal"
        };
        return Err(EntityError::new(p.line(1), format!("108 at D {} {why}", p.de)));
    }
    let n = n / len;
    let o = n * (d / len);
    let (e1, e2) = n.any_orthonormal_pair();
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for q in extent {
        let st = DVec2::new((*q - o).dot(e1), (*q - o).dot(e2));
        (lo, hi) = (lo.min(st), hi.max(st));
    }
    let pad = (hi - lo).max_element().max(1e-12) * 0.01;
    let (lo, hi) = (lo - pad, hi + pad);
    let corner = |s: f64, t: f64| {
        let q = o + e1 * s + e2 * t;
        [q.x, q.y, q.z, 1.0]
    };
    let pts = vec![corner(lo.x, lo.y), corner(hi.x, lo.y), corner(lo.x, hi.y), corner(hi.x, hi.y)];
    Ok(NurbsSurface {
        deg: [1, 1],
        n: [2, 2],
        knots: [vec![lo.x, lo.x, hi.x, hi.x], vec![lo.y, lo.y, hi.y, hi.y]],
        pts,
        rational: false,
    })
}

/// A 122 tabulated cylinder `S(u, v) = C(t) + v (L - C(t0))`, `t = t0 + u (t1 - t0)`, as the
/// exact NURBS of degree 1 in v over the directrix (knots normalized to `[0, 1]`).
fn tabulated_cylinder(model: &Model, p: &super::params::Params) -> R<NurbsSurface> {
    let (c, xf) = model_curve(model, p.int(1)?, p.line(1))?;
    let l = DVec3::new(p.real(2)?, p.real(3)?, p.real(4)?);
    let [t0, t1] = c.domain();
    let offset = l - xf.transform_point3(c.eval3(t0));
    let knots: Vec<f64> = c.knots.iter().map(|k| (k - t0) / (t1 - t0)).collect();
    let row: Vec<[f64; 4]> = c
        .pts
        .iter()
        .map(|h| {
            let q = xf.transform_point3(project(*h)) * h[3];
            [q.x, q.y, q.z, h[3]]
        })
        .collect();
    let top: Vec<[f64; 4]> =
        row.iter().map(|h| [h[0] + offset.x * h[3], h[1] + offset.y * h[3], h[2] + offset.z * h[3], h[3]]).collect();
    let n = row.len();
    Ok(NurbsSurface {
        deg: [c.deg, 1],
        n: [n, 2],
        knots: [knots, vec![0.0, 0.0, 1.0, 1.0]],
        pts: [row, top].concat(),
        rational: c.rational,
    })
}

fn line(model: &Model, ptr: i64, from: usize) -> R<(DVec3, DVec3, &Entry)> {
    let e = model.entry(ptr, from)?;
    if e.etype != 110 {
        let msg = format!("120 curve D {} is entity type {}; only 110 lines are supported yet", e.de, e.etype);
        return Err(EntityError::new(e.line, msg));
    }
    let (c, xf) = model_curve(model, ptr, from)?;
    Ok((xf.transform_point3(project(c.pts[0])), xf.transform_point3(project(c.pts[1])), e))
}

impl Surface {
    /// Reads a 128 or a 120 (axis line, generatrix line, start and terminate angles).
    /// Reads a surface entity; `extent`: model-space points a 108 plane must cover when it has
    /// no bounding curve of its own (a 144's trim curves).
    pub fn read(model: &Model, e: &Entry, extent: &[DVec3]) -> R<Self> {
        let p = model.params(e)?;
        match e.etype {
            108 => {
                let mut pts = extent.to_vec();
                if p.int(5)? != 0 {
                    pts.extend(model_curve_points(model, p.int(5)?, p.line(5))?);
                }
                Ok(Self::Nurbs(plane(&p, &pts)?))
            }
            128 => Ok(Self::Nurbs(NurbsSurface::from_params(&p)?)),
            114 => Ok(Self::Spline(SplineSurface::from_params(&p)?)),
            122 => Ok(Self::Nurbs(tabulated_cylinder(model, &p)?)),
            118 => {
                let curves = [model_curve(model, p.int(1)?, p.line(1))?, model_curve(model, p.int(2)?, p.line(2))?];
                let reversed = p.int(3)? == 1;
                let arc_tables = (e.form == 0).then(|| [arc_table(&curves[0]), arc_table(&curves[1])]);
                Ok(Self::Ruled(Ruled { curves, reversed, arc_tables }))
            }
            120 => {
                let (p0, p1, axis) = line(model, p.int(1)?, p.line(1))?;
                let g = model.entry(p.int(2)?, p.line(2))?;
                let generatrix = match g.etype {
                    126 => {
                        let (c, xf) = model_curve(model, p.int(2)?, p.line(2))?;
                        Generatrix::Curve(c, xf)
                    }
                    _ => {
                        let (a, b, _) = line(model, p.int(2)?, p.line(2))?;
                        Generatrix::Line(a, b)
                    }
                };
                let angles = [p.real(3)?, p.real(4)?];
                let d = (p1 - p0).normalize_or_zero();
                let span = angles[1] - angles[0];
                if d == DVec3::ZERO || span.is_nan() || span <= 0.0 || span > 7.0 {
                    let msg = format!("120 at D {}: a zero-length axis (D {}) or bad angles {angles:?}", e.de, axis.de);
                    return Err(EntityError::new(e.line, msg));
                }
                Ok(Self::Revolution(Revolution { p: p0, d, generatrix, angles }))
            }
            t => {
                let msg = format!("surface D {} is entity type {t}, which is not supported yet", e.de);
                Err(EntityError::new(e.line, msg))
            }
        }
    }

    /// Degrees in s and t of the source, and whether it is rational.
    pub fn degree(&self) -> ((u32, u32), bool) {
        match self {
            Self::Nurbs(n) => ((n.deg[0] as u32, n.deg[1] as u32), n.rational),
            Self::Revolution(r) => match &r.generatrix {
                Generatrix::Line(..) => ((1, 2), true),
                Generatrix::Curve(c, _) => ((c.deg as u32, 2), true),
            },
            Self::Spline(_) => ((3, 3), false),
            Self::Ruled(r) => {
                let [(a, _), (b, _)] = &r.curves;
                ((a.deg.max(b.deg) as u32, 1), a.rational || b.rational || r.arc_tables.is_some())
            }
            Self::AngleS(a) => a.inner.degree(),
        }
    }

    pub fn domain(&self) -> [[f64; 2]; 2] {
        match self {
            Self::Nurbs(s) => s.domain(),
            Self::Revolution(r) => [r.generatrix.domain(), r.angles],
            Self::Spline(s) => s.domain(),
            Self::Ruled(_) => [[0.0, 1.0], [0.0, 1.0]],
            Self::AngleS(a) => a.inner.domain(),
        }
    }

    pub fn eval(&self, s: f64, t: f64) -> DVec3 {
        match self {
            Self::Nurbs(n) => n.eval(s, t),
            Self::Revolution(r) => r.eval(s, t),
            Self::Spline(p) => p.eval(s, t),
            Self::Ruled(r) => r.eval(s, t),
            Self::AngleS(a) => a.inner.eval(a.arcs.param(s), t),
        }
    }

    /// Points whose bounds contain the surface (control points; a 120's sampled frame).
    pub fn hull_points(&self) -> Vec<DVec3> {
        match self {
            Self::Nurbs(n) => n.pts.iter().map(|h| project(*h)).collect(),
            Self::Spline(s) => s.pieces().iter().flat_map(|piece| piece.pts.iter().map(|h| project(*h))).collect(),
            Self::Ruled(r) => {
                (0..=32).flat_map(|k| [r.eval(k as f64 / 32.0, 0.0), r.eval(k as f64 / 32.0, 1.0)]).collect()
            }
            Self::Revolution(r) => {
                let [u0, u1] = r.generatrix.domain();
                let mut pts = Vec::new();
                for k in 0..=16 {
                    let t = r.angles[0] + (r.angles[1] - r.angles[0]) * k as f64 / 16.0;
                    for i in 0..=16 {
                        pts.push(r.eval(u0 + (u1 - u0) * i as f64 / 16.0, t));
                    }
                }
                pts
            }
            Self::AngleS(a) => a.inner.hull_points(),
        }
    }

    /// Converts to patches; returns the number of Bézier pieces before any subdivision, or
    /// why a piece cannot be traced.
    pub fn to_patches(
        &self,
        conversion: Conversion,
        tol: f64,
        out: &mut Vec<Converted>,
        stats: &mut ConvertStats,
    ) -> Result<usize, String> {
        Ok(match self {
            Self::Nurbs(n) => pieces_to_patches(&n.bezier_pieces(), conversion, tol, out, stats)?,
            Self::Spline(s) => pieces_to_patches(&s.pieces(), conversion, tol, out, stats)?,
            // Form 1 exact (form 0 joins by arc length, which no rational patch does), within the
            // renderer's degree.
            Self::Ruled(r)
                if conversion == Conversion::Exact
                    && r.arc_tables.is_none()
                    && match r.exact_degree() {
                        (p, true) => 2 * p <= renderer::geometry::rational_patch::MAX_DEGREE,
                        _ => true,
                    } =>
            {
                r.exact_patches(out, stats)?
            }
            Self::Ruled(r) => {
                let breaks = r.breaks();
                for u in breaks.windows(2) {
                    stats.approximated_pieces += 1;
                    fit(&|s, t| r.eval(s, t), [u[0], u[1]], [0.0, 1.0], tol, 0, out, stats);
                }
                breaks.len() - 1
            }
            Self::Revolution(r) if conversion == Conversion::Exact => r.exact_patches(out, stats)?,
            Self::Revolution(r) => {
                let [t0, t1] = r.angles;
                let n = ((t1 - t0) / std::f64::consts::FRAC_PI_2 - 1e-9).ceil().max(1.0) as usize;
                let breaks = r.generatrix.breaks();
                for k in 0..n {
                    let t = [t0 + (t1 - t0) * k as f64 / n as f64, t0 + (t1 - t0) * (k + 1) as f64 / n as f64];
                    for u in breaks.windows(2) {
                        stats.approximated_pieces += 1;
                        fit(&|s, t| r.eval(s, t), [u[0], u[1]], t, tol, 0, out, stats);
                    }
                }
                n * (breaks.len() - 1)
            }
            Self::AngleS(a) if conversion == Conversion::Exact => a.exact_patches(tol, out, stats)?,
            Self::AngleS(a) => {
                // Bicubics over the exact pieces' rectangles, fitted in the angle.
                let mut exact = Vec::new();
                let n = a.exact_patches(tol, &mut exact, &mut ConvertStats::default())?;
                for c in &exact {
                    stats.approximated_pieces += 1;
                    fit(&|s, t| self.eval(s, t), c.s, c.t, tol, 0, out, stats);
                }
                n
            }
        })
    }
}

fn pieces_to_patches(
    pieces: &[SurfacePiece],
    conversion: Conversion,
    tol: f64,
    out: &mut Vec<Converted>,
    stats: &mut ConvertStats,
) -> Result<usize, String> {
    for piece in pieces {
        piece_to_patches(piece, conversion, tol, out, stats)?;
    }
    Ok(pieces.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn revolution_of_a_line_is_a_cylinder() {
        let r = Revolution {
            p: DVec3::ZERO,
            d: DVec3::Z,
            generatrix: Generatrix::Line(DVec3::new(2.0, 0.0, 0.0), DVec3::new(2.0, 0.0, 3.0)),
            angles: [0.0, std::f64::consts::TAU],
        };
        let q = r.eval(0.5, std::f64::consts::FRAC_PI_2); // counter-clockwise about +z
        assert!((q - DVec3::new(0.0, 2.0, 1.5)).length() < 1e-12, "{q}");
        let s = Surface::Revolution(r);
        let (mut out, mut st) = (Vec::new(), ConvertStats::default());
        assert_eq!(s.to_patches(Conversion::Exact, 1e-5, &mut out, &mut st), Ok(4));
        let mut max: f64 = 0.0;
        for c in &out {
            for (u, v) in [(0.3, 0.2), (0.9, 0.5), (0.5, 0.77)] {
                let st = c.st(u, v);
                let want = s.eval(st.x, st.y);
                max = max.max((c.patch.eval(u, v) - want).length());
            }
        }
        assert!(max < 1e-14 && st.unmet == 0, "{max}");
    }
}
