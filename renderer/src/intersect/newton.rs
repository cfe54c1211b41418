//! Newton iteration for `F(u, v) = (n1 . (S - o), n2 . (S - o)) = 0` (Kajiya 1982; Martin et
//! al. 2000, "Practical ray tracing of trimmed NURBS surfaces").

use crate::geometry::surface::BezierSurface;
use crate::intersect::RayPlanes;
use glam::DVec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// Converged at `(u, v)` with surface point `point`; `next` is the Newton step the
    /// converged point would take, for [`polish`].
    Converged { u: f64, v: f64, point: DVec3, steps: u32, next: (f64, f64) },
    /// Diverged, left the patch, or met a near-singular Jacobian.
    Failed,
}

/// Runs Newton from `(u, v)` until the residual is below `tol` (world units).
#[inline]
pub fn solve<S: BezierSurface>(patch: &S, rp: &RayPlanes, mut u: f64, mut v: f64, tol: f64, max_steps: u32) -> Outcome {
    let mut prev = f64::INFINITY;
    for step in 0..=max_steps {
        let sp = patch.eval_derivs(u, v);
        let q = sp.p - rp.origin;
        let (f1, f2) = (rp.n1.dot(q), rp.n2.dot(q));
        let r = f1.abs().max(f2.abs());
        let (a, b) = (rp.n1.dot(sp.du), rp.n1.dot(sp.dv));
        let (c, d) = (rp.n2.dot(sp.du), rp.n2.dot(sp.dv));
        let det = a * d - b * c;
        let scale = (a * a + b * b + c * c + d * d).max(f64::MIN_POSITIVE);
        let regular = det.abs() > 1e-12 * scale;
        let next = if regular { ((d * f1 - b * f2) / det, (a * f2 - c * f1) / det) } else { (0.0, 0.0) };
        if r <= tol {
            return Outcome::Converged { u, v, point: sp.p, steps: step, next };
        }
        if step == max_steps || !(r < 4.0 * prev) || !regular {
            return Outcome::Failed;
        }
        prev = r;
        u -= next.0;
        v -= next.1;
        if !(u > -0.5 && u < 1.5 && v > -0.5 && v < 1.5) {
            return Outcome::Failed;
        }
    }
    Outcome::Failed
}

/// Takes the pending step `next` from a converged root: squares its residual, so that t is
/// exact to rounding where it decides (a ray leaving its own surface at a grazing angle).
#[inline]
pub fn polish<S: BezierSurface>(patch: &S, u: f64, v: f64, next: (f64, f64)) -> (f64, f64, DVec3) {
    if next.0.abs() > 1e-4 || next.1.abs() > 1e-4 || !(next.0.is_finite() && next.1.is_finite()) {
        return (u, v, patch.eval(u, v)); // not a converged root after all: keep it as it was
    }
    let (nu, nv) = (u - next.0, v - next.1);
    (nu, nv, patch.eval(nu, nv))
}
