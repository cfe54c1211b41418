//! The surfaces a 144 (or a bare entity) can draw: a 128 B-spline surface, or a 120 surface of
//! revolution of a line (cones, cylinders, annuli: what SolidWorks and Open CASCADE write),
//! parameterized as IGES says, `(u, theta)` with `u` along the generatrix's own parameter
//! and `theta` the angle in radians, so that 144 trims apply unchanged.

use glam::DVec3;

use super::convert::{ConvertStats, Converted, fit, piece_to_bicubic};
use super::model::{Entry, Model};
use super::nurbs::{NurbsSurface, project};
use super::params::{EntityError, R};

/// A 120 whose generatrix is a 110 line: `S(u, theta)` is the point `a + u (b - a)` rotated
/// by `theta` about the axis line through `p` with unit direction `d`.
#[derive(Clone, Debug)]
pub struct Revolution {
    pub p: DVec3,
    pub d: DVec3,
    pub a: DVec3,
    pub b: DVec3,
    pub angles: [f64; 2],
}

impl Revolution {
    pub fn eval(&self, u: f64, theta: f64) -> DVec3 {
        let v = self.a + (self.b - self.a) * u - self.p;
        let (s, c) = theta.sin_cos();
        self.p + v * c + self.d.cross(v) * s + self.d * (self.d.dot(v) * (1.0 - c))
    }
}

#[derive(Clone, Debug)]
pub enum Surface {
    Nurbs(NurbsSurface),
    Revolution(Revolution),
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
            120 => {
                let (p0, p1, axis) = line(model, p.int(1)?, p.line(1))?;
                let (a, b, _) = line(model, p.int(2)?, p.line(2))?;
                let angles = [p.real(3)?, p.real(4)?];
                let d = (p1 - p0).normalize_or_zero();
                if d == DVec3::ZERO || !(angles[1] > angles[0]) || angles[1] - angles[0] > 7.0 {
                    let msg = format!("120 at D {}: a zero-length axis (D {}) or bad angles {angles:?}", e.de, axis.de);
                    return Err(EntityError::new(e.line, msg));
                }
                Ok(Self::Revolution(Revolution { p: p0, d, a, b, angles }))
            }
            t => {
                let msg = format!("surface D {} is entity type {t}, which is not supported yet", e.de);
                Err(EntityError::new(e.line, msg))
            }
        }
    }

    pub fn domain(&self) -> [[f64; 2]; 2] {
        match self {
            Self::Nurbs(s) => s.domain(),
            Self::Revolution(r) => [[0.0, 1.0], r.angles],
        }
    }

    pub fn eval(&self, s: f64, t: f64) -> DVec3 {
        match self {
            Self::Nurbs(n) => n.eval(s, t),
            Self::Revolution(r) => r.eval(s, t),
        }
    }

    /// Points whose bounds contain the surface (control points; a 120's sampled frame).
    pub fn hull_points(&self) -> Vec<DVec3> {
        match self {
            Self::Nurbs(n) => n.pts.iter().map(|h| project(*h)).collect(),
            Self::Revolution(r) => (0..=16)
                .flat_map(|k| {
                    let t = r.angles[0] + (r.angles[1] - r.angles[0]) * k as f64 / 16.0;
                    [r.eval(0.0, t), r.eval(1.0, t)]
                })
                .collect(),
        }
    }

    /// Converts to bicubic patches; returns the number of Bézier pieces before subdivision.
    pub fn to_patches(&self, tol: f64, out: &mut Vec<Converted>, stats: &mut ConvertStats) -> usize {
        match self {
            Self::Nurbs(n) => {
                let pieces = n.bezier_pieces();
                for piece in &pieces {
                    piece_to_bicubic(piece, tol, out, stats);
                }
                pieces.len()
            }
            Self::Revolution(r) => {
                let [t0, t1] = r.angles;
                let n = ((t1 - t0) / std::f64::consts::FRAC_PI_2 - 1e-9).ceil().max(1.0) as usize;
                for k in 0..n {
                    let t = [t0 + (t1 - t0) * k as f64 / n as f64, t0 + (t1 - t0) * (k + 1) as f64 / n as f64];
                    stats.approximated_pieces += 1;
                    fit(&|s, t| r.eval(s, t), [0.0, 1.0], t, tol, 0, out, stats);
                }
                n
            }
        }
    }
}
