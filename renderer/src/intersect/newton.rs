//! Newton iteration for `F(u, v) = (n1 . (S - o), n2 . (S - o)) = 0` (Kajiya 1982; Martin et
//! al. 2000, "Practical ray tracing of trimmed NURBS surfaces").

use crate::geometry::bezier_patch::BezierPatch;
use crate::intersect::RayPlanes;
use glam::DVec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    Converged {
        u: f64,
        v: f64,
        point: DVec3,
        steps: u32,
    },
    /// Diverged, left the patch, or met a near-singular Jacobian.
    Failed,
}

/// Runs Newton from `(u, v)` until the residual is below `tol` (world units).
#[inline]
pub fn solve(patch: &BezierPatch, rp: &RayPlanes, mut u: f64, mut v: f64, tol: f64, max_steps: u32) -> Outcome {
    let mut prev = f64::INFINITY;
    for step in 0..=max_steps {
        let sp = patch.eval_derivs(u, v);
        let q = sp.p - rp.origin;
        let (f1, f2) = (rp.n1.dot(q), rp.n2.dot(q));
        let r = f1.abs().max(f2.abs());
        if r <= tol {
            return Outcome::Converged { u, v, point: sp.p, steps: step };
        }
        if step == max_steps || !(r < 4.0 * prev) {
            return Outcome::Failed;
        }
        prev = r;
        let (a, b) = (rp.n1.dot(sp.du), rp.n1.dot(sp.dv));
        let (c, d) = (rp.n2.dot(sp.du), rp.n2.dot(sp.dv));
        let det = a * d - b * c;
        let scale = (a * a + b * b + c * c + d * d).max(f64::MIN_POSITIVE);
        if !(det.abs() > 1e-12 * scale) {
            return Outcome::Failed;
        }
        let inv = 1.0 / det;
        u -= (d * f1 - b * f2) * inv;
        v -= (a * f2 - c * f1) * inv;
        if !(u > -0.5 && u < 1.5 && v > -0.5 && v < 1.5) {
            return Outcome::Failed;
        }
    }
    Outcome::Failed
}

/// One Newton step from a converged root: squares its residual.
#[inline]
pub fn polish(patch: &BezierPatch, rp: &RayPlanes, u: f64, v: f64) -> (f64, f64, DVec3) {
    let sp = patch.eval_derivs(u, v);
    let q = sp.p - rp.origin;
    let (f1, f2) = (rp.n1.dot(q), rp.n2.dot(q));
    let (a, b) = (rp.n1.dot(sp.du), rp.n1.dot(sp.dv));
    let (c, d) = (rp.n2.dot(sp.du), rp.n2.dot(sp.dv));
    let det = a * d - b * c;
    if det == 0.0 || !det.is_finite() {
        return (u, v, sp.p);
    }
    let (nu, nv) = (u - (d * f1 - b * f2) / det, v - (a * f2 - c * f1) / det);
    if (nu - u).abs() > 1e-6 || (nv - v).abs() > 1e-6 {
        return (u, v, sp.p); // not a converged root after all: keep it as it was
    }
    (nu, nv, patch.eval(nu, nv))
}
