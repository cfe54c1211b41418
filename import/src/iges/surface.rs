//! The surfaces a 144 (or a bare entity) can draw: a 128 B-spline surface, or a 120 surface of
//! revolution of a 110 line (cones, cylinders, annuli) or of a 126 B-spline curve,
//! parameterized as IGES says, `(u, theta)` with `u` along the generatrix's own parameter
//! and `theta` the angle in radians, so that 144 trims apply unchanged.

use glam::{DAffine3, DVec3};

use super::convert::{ConvertStats, Converted, fit, piece_to_bicubic};
use super::model::{Entry, Model};
use super::nurbs::{NurbsCurve, NurbsSurface, SurfacePiece, project};
use super::params::{EntityError, R};
use super::spline::SplineSurface;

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
    pub fn eval(&self, u: f64, theta: f64) -> DVec3 {
        let v = self.generatrix.eval(u) - self.p;
        let (s, c) = theta.sin_cos();
        self.p + v * c + self.d.cross(v) * s + self.d * (self.d.dot(v) * (1.0 - c))
    }
}

#[derive(Clone, Debug)]
pub enum Surface {
    Nurbs(NurbsSurface),
    Revolution(Revolution),
    Spline(SplineSurface),
}

fn line(model: &Model, ptr: i64, from: usize) -> R<(DVec3, DVec3, &Entry)> {
    let e = model.entry(ptr, from)?;
    if e.etype != 110 {
        let msg = format!("120 curve D {} is entity type {}; only 110 lines are supported yet", e.de, e.etype);
        return Err(EntityError::new(e.line, msg));
    }
    let p = model.params(e)?;
    let xf = model.transform(e)?;
    let a = xf.transform_point3(DVec3::new(p.real(1)?, p.real(2)?, p.real(3)?));
    let b = xf.transform_point3(DVec3::new(p.real(4)?, p.real(5)?, p.real(6)?));
    Ok((a, b, e))
}

impl Surface {
    /// Reads a 128 or a 120 (axis line, generatrix line, start and terminate angles).
    pub fn read(model: &Model, e: &Entry) -> R<Self> {
        let p = model.params(e)?;
        match e.etype {
            128 => Ok(Self::Nurbs(NurbsSurface::from_params(&p)?)),
            114 => Ok(Self::Spline(SplineSurface::from_params(&p)?)),
            120 => {
                let (p0, p1, axis) = line(model, p.int(1)?, p.line(1))?;
                let g = model.entry(p.int(2)?, p.line(2))?;
                let generatrix = match g.etype {
                    126 => Generatrix::Curve(NurbsCurve::from_params(&model.params(g)?)?, model.transform(g)?),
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
        }
    }

    pub fn domain(&self) -> [[f64; 2]; 2] {
        match self {
            Self::Nurbs(s) => s.domain(),
            Self::Revolution(r) => [r.generatrix.domain(), r.angles],
            Self::Spline(s) => s.domain(),
        }
    }

    pub fn eval(&self, s: f64, t: f64) -> DVec3 {
        match self {
            Self::Nurbs(n) => n.eval(s, t),
            Self::Revolution(r) => r.eval(s, t),
            Self::Spline(p) => p.eval(s, t),
        }
    }

    /// Points whose bounds contain the surface (control points; a 120's sampled frame).
    pub fn hull_points(&self) -> Vec<DVec3> {
        match self {
            Self::Nurbs(n) => n.pts.iter().map(|h| project(*h)).collect(),
            Self::Spline(s) => s.pieces().iter().flat_map(|piece| piece.pts.iter().map(|h| project(*h))).collect(),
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
        }
    }

    /// Converts to bicubic patches; returns the number of Bézier pieces before subdivision.
    pub fn to_patches(&self, tol: f64, out: &mut Vec<Converted>, stats: &mut ConvertStats) -> usize {
        match self {
            Self::Nurbs(n) => pieces_to_bicubic(&n.bezier_pieces(), tol, out, stats),
            Self::Spline(s) => pieces_to_bicubic(&s.pieces(), tol, out, stats),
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
        }
    }
}

fn pieces_to_bicubic(pieces: &[SurfacePiece], tol: f64, out: &mut Vec<Converted>, stats: &mut ConvertStats) -> usize {
    for piece in pieces {
        piece_to_bicubic(piece, tol, out, stats);
    }
    pieces.len()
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
        assert_eq!(s.to_patches(1e-5, &mut out, &mut st), 4);
        let mut max: f64 = 0.0;
        for c in &out {
            for (u, v) in [(0.3, 0.2), (0.9, 0.5), (0.5, 0.77)] {
                let want = s.eval(c.s[0] + (c.s[1] - c.s[0]) * u, c.t[0] + (c.t[1] - c.t[0]) * v);
                max = max.max((c.patch.eval(u, v) - want).length());
            }
        }
        assert!(max < 1e-5 && st.unmet == 0, "{max}");
    }
}
