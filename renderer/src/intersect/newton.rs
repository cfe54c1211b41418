//! Newton iteration for `F(u, v) = (n1 . (S - o), n2 . (S - o)) = 0` (Kajiya 1982; Martin et
//! al. 2000, "Practical ray tracing of trimmed NURBS surfaces").

use crate::geometry::surface::BezierSurface;
use crate::intersect::RayPlanes;
use glam::DVec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// Converged at `(u, v)` with surface point `point`; `next` is the Newton step the
    /// converged point would take and `shift` that step along the tangents, for [`polish`].
    Converged { u: f64, v: f64, point: DVec3, shift: DVec3, steps: u32, next: (f64, f64) },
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
            let shift = sp.du * next.0 + sp.dv * next.1;
            return Outcome::Converged { u, v, point: sp.p, shift, steps: step, next };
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

/// Steps this small (in parameter units) are taken along the tangents: the surface's
/// curvature moves the point by `|S''| step^2 / 2`, below rounding.
const TANGENT_STEP: f64 = 1e-8;

/// Takes the pending step `next` from a converged root at `(u, v)` (its `point`, and `shift`,
/// the step along the tangents there): squares its residual, so that t is exact to rounding
/// where it decides (a ray leaving its own surface at a grazing angle). A tiny step moves the
/// point along its tangents, a larger one evaluates the patch there.
#[inline]
pub fn polish<S: BezierSurface>(
    patch: &S,
    (u, v): (f64, f64),
    point: DVec3,
    shift: DVec3,
    next: (f64, f64),
) -> (f64, f64, DVec3) {
    if next.0.abs() > 1e-4 || next.1.abs() > 1e-4 || !(next.0.is_finite() && next.1.is_finite()) {
        return (u, v, point); // not a converged root after all: keep it as it was
    }
    let (nu, nv) = (u - next.0, v - next.1);
    if next.0.abs().max(next.1.abs()) <= TANGENT_STEP {
        return (nu, nv, point - shift);
    }
    (nu, nv, patch.eval(nu, nv))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bezier_patch::BezierPatch;
    use crate::math::Ray;

    #[test]
    fn a_polish_along_the_tangents_lands_where_the_patch_is() {
        // z = x^2 + y^2 over [-1, 1]^2, rays straight down and slanted: wherever the pending
        // step is small enough to be taken along the tangents, the point is the patch's own
        // there to rounding (a few units in the last place).
        let xs = [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0];
        let sq = [1.0, -1.0 / 3.0, -1.0 / 3.0, 1.0];
        let p = BezierPatch::new(std::array::from_fn(|k| DVec3::new(xs[k % 4], xs[k / 4], sq[k % 4] + sq[k / 4])));
        let mut taken = 0;
        for k in 0..200 {
            let (x, y) = ((k % 20) as f64 / 10.0 - 0.95, (k / 20) as f64 / 5.0 - 0.9);
            let ray = Ray::new(DVec3::new(x, y, 5.0), DVec3::new(0.3 * x, -0.2, -1.0));
            let rp = RayPlanes::new(&ray);
            // A loose tolerance, so that the pending step is not yet below rounding.
            let Outcome::Converged { u, v, point, shift, next, .. } = solve(&p, &rp, 0.5, 0.5, 1e-7, 8) else {
                continue;
            };
            let (nu, nv, q) = polish(&p, (u, v), point, shift, next);
            assert_eq!((nu, nv), (u - next.0, v - next.1));
            if next.0.abs().max(next.1.abs()) <= TANGENT_STEP {
                taken += 1;
                let e = p.eval(nu, nv);
                assert!((q - e).length() <= 8.0 * f64::EPSILON * e.length(), "ray {k}: {q} against {e}");
            }
        }
        assert!(taken > 50, "{taken} polished along the tangents");
    }
}
