//! Rays against ruled rational patches, of degree 1 in one direction (the cylinders, cones,
//! extrusions and planes of CAD data, lofts between two curves): on such a patch the ray's two
//! planes are linear in the ruling parameter `v`, `F_k(u, v) = P_k(u) + v (Q_k(u) - P_k(u))`,
//! so the ray meets the patch only where `R(u) = P_1 Q_2 - P_2 Q_1` vanishes (the system's
//! determinant), with `v` then given by either plane. `R` has degree `2m` in Bernstein form
//! over the sub-patch's range; its roots are isolated by the sign changes of its coefficients
//! (the variation-diminishing property, Lane & Riesenfeld 1981) and refined by the Illinois
//! method, so a miss is proved by one sign test and no root is left to Newton's luck. This is
//! Ramsey, Potter & Hansen 2004 ("Ray bilinear patch intersections") for rational `(m, 1)`
//! patches. Anything unsure (a ruling along the ray, a cluster of roots, an exact zero at an
//! end, a root Newton does not confirm) is handed back to the general intersector.

use glam::DVec4;

use crate::geometry::bernstein::{BINOMIAL, bernstein, restrict_grid, split_line};
use crate::geometry::bezier_patch::Lerp;
use crate::geometry::rational_patch::{MAX_DEGREE, RationalPatch};
use crate::geometry::subpatch::SubPatch;
use crate::intersect::{IntersectSettings, Keep, PatchHit, Query, RayPlanes, admissible, kept, newton};
use crate::stats::{self, Event};

/// The most roots one sub-patch may hold before the general intersector takes over.
const MAX_ROOTS: usize = 8;
/// Halvings of the range before a cluster of roots is left to the general intersector.
const MAX_DEPTH: u32 = 30;
const D: usize = 2 * MAX_DEGREE + 1;

/// Whether `patch` is ruled: degree 1 in `u` or `v`.
#[inline]
pub fn is_ruled(patch: &RationalPatch) -> bool {
    patch.deg[0] == 1 || patch.deg[1] == 1
}

/// Intersects the ruled `patch`'s sub-patch `sub` as [`crate::intersect::intersect_subpatch`]
/// does; returns `false`, having reported nothing, where it leaves the answer to it.
#[allow(clippy::too_many_arguments)]
pub fn intersect_ruled(
    patch: &RationalPatch,
    diag: f64,
    sub: &SubPatch,
    rp: &RayPlanes,
    (t_min, t_max): (f64, f64),
    query: Query,
    leaving: Option<(f64, f64)>,
    keep: Keep,
    s: &IntersectSettings,
    found: &mut impl FnMut(PatchHit),
) -> bool {
    if leaving.is_some() && !sub.may_fold_for(rp.unit) {
        return true; // crossed at most once, where the ray leaves it (as the general path)
    }
    stats::count(Event::Ruled);
    let [m, n] = patch.deg;
    // The polynomial runs along `a` (u unless the patch is ruled along u), the rulings along `b`.
    let along_u = n == 1;
    let d = if along_u { m } else { n };
    let e = s.edge_margin;
    let (u0, u1, v0, v1) = (sub.u0 as f64, sub.u1 as f64, sub.v0 as f64, sub.v1 as f64);
    let ((a0, a1), (b0, b1)) = if along_u { ((u0, u1), (v0, v1)) } else { ((v0, v1), (u0, u1)) };
    // The planes' values at the control points, `n_k . (X - W o)`: P at b = 0, Q at b = 1.
    let (mut p, mut q) = ([[0.0; MAX_DEGREE + 1]; 2], [[0.0; MAX_DEGREE + 1]; 2]);
    let plane = |h: DVec4| {
        let x = h.truncate() - rp.origin * h.w;
        [rp.n1.dot(x), rp.n2.dot(x)]
    };
    for i in 0..=d {
        let (h0, h1) =
            if along_u { (patch.cp[i], patch.cp[i + m + 1]) } else { (patch.cp[2 * i], patch.cp[2 * i + 1]) };
        let (c0, c1) = (plane(h0), plane(h1));
        for k in 0..2 {
            p[k][i] = c0[k];
            q[k][i] = c1[k];
        }
    }
    // R = P1 Q2 - P2 Q1 in the Bernstein basis of degree 2d (the product rule of Farouki &
    // Rajan 1988).
    let mut r = [0.0; D];
    for i in 0..=d {
        for j in 0..=d {
            let w = BINOMIAL[d][i] * BINOMIAL[d][j];
            r[i + j] += w * (p[0][i] * q[1][j] - p[1][i] * q[0][j]);
        }
    }
    let scale = (0..=d).map(|i| p[0][i].abs().max(p[1][i].abs())).fold(0.0, f64::max)
        * (0..=d).map(|i| q[0][i].abs().max(q[1][i].abs())).fold(0.0, f64::max);
    let mut big: f64 = 0.0;
    for (k, c) in r[..=2 * d].iter_mut().enumerate() {
        *c /= BINOMIAL[2 * d][k];
        big = big.max(c.abs());
    }
    if !(big > 1e-9 * scale) {
        // Identically zero to rounding: rulings along the ray (or NaNs).
        return false;
    }
    // Over the sub-patch's range, with the edge margin either side.
    let (lo, hi) = (a0 - e, a1 + e);
    restrict_grid(&mut r[..=2 * d], [2 * d, 0], lo, hi, 0.0, 1.0);
    let mut roots = Roots { s: [0.0; MAX_ROOTS], len: 0 };
    if isolate(&r[..=2 * d], 0.0, 1.0, 0, &mut roots).is_err() {
        return false;
    }
    if roots.len == 0 {
        return true;
    }
    // Each root's ruling parameter from the plane it is better conditioned in, then the
    // point, confirmed and polished by Newton on the surface itself.
    let (tol, guard) = (s.newton_tolerance * diag, crate::intersect::EDGE_GUARD * e * diag);
    let ruling = (0..=d).map(|i| (q[0][i] - p[0][i]).abs().max((q[1][i] - p[1][i]).abs())).fold(0.0, f64::max);
    let mut hits = [None; MAX_ROOTS];
    for (slot, &sr) in hits.iter_mut().zip(&roots.s[..roots.len]) {
        let a = lo + sr * (hi - lo);
        let mut basis = [0.0; MAX_DEGREE + 1];
        bernstein(d, a, &mut basis);
        let at = |c: &[f64; MAX_DEGREE + 1]| c[..=d].iter().zip(&basis).map(|(c, b)| c * b).sum::<f64>();
        let (pa, da) = ([at(&p[0]), at(&p[1])], [at(&q[0]) - at(&p[0]), at(&q[1]) - at(&p[1])]);
        let k = if da[0].abs() >= da[1].abs() { 0 } else { 1 };
        if !(da[k].abs() > 1e-9 * ruling) {
            return false; // the ruling here lies along the ray
        }
        let b = -pa[k] / da[k];
        if !(b >= b0 - e && b <= b1 + e) {
            continue;
        }
        let (u, v) = if along_u { (a, b) } else { (b, a) };
        let newton::Outcome::Converged { u, v, point, shift, next, steps } =
            newton::solve(patch, rp, u, v, tol, s.newton_max_steps)
        else {
            return false;
        };
        let (u, v, point) = newton::polish(patch, (u, v), point, shift, next);
        let inside = u >= u0 - e && u <= u1 + e && v >= v0 - e && v <= v1 + e;
        let t = rp.t_of(point);
        if inside && t > t_min && t < t_max && admissible(u, v, point, rp, guard) {
            *slot = Some(PatchHit { t, u, v, point, steps: steps + 1, fallback: false });
        }
    }
    let mut hits = hits[..roots.len].iter().flatten().copied();
    match query {
        Query::All => hits.for_each(found),
        Query::Any => {
            if let Some(h) = hits.find(|h| kept(keep, h.u, h.v)) {
                found(h);
            }
        }
        Query::Closest => {
            if let Some(h) = hits.filter(|h| kept(keep, h.u, h.v)).min_by(|a, b| a.t.total_cmp(&b.t)) {
                found(h);
            }
        }
    }
    true
}

struct Roots {
    /// Roots in the restricted range's `[0, 1]`, in increasing order.
    s: [f64; MAX_ROOTS],
    len: usize,
}

/// Sign changes of the coefficients, zeros skipped.
fn variations(c: &[f64]) -> usize {
    let mut last = 0.0;
    let mut n = 0;
    for &x in c {
        if x != 0.0 {
            if last * x < 0.0 {
                n += 1;
            }
            last = x;
        }
    }
    n
}

/// The roots in `(lo, hi)` of the polynomial with Bernstein coefficients `c` over that range:
/// none where they have one sign, exactly one where they change sign once, else the halves.
/// `Err` where a root sits on an end (a zero end coefficient), there are too many, or they
/// cluster closer than `2^-MAX_DEPTH` of the range.
fn isolate(c: &[f64], lo: f64, hi: f64, depth: u32, roots: &mut Roots) -> Result<(), ()> {
    let last = c.len() - 1;
    if c[0] == 0.0 || c[last] == 0.0 {
        return Err(());
    }
    match variations(c) {
        0 => Ok(()),
        1 => {
            if roots.len == MAX_ROOTS {
                return Err(());
            }
            roots.s[roots.len] = lo + (hi - lo) * illinois(c);
            roots.len += 1;
            Ok(())
        }
        _ if depth >= MAX_DEPTH => Err(()),
        _ => {
            let (mut left, mut right) = ([0.0; D], [0.0; D]);
            let (left, right) = (&mut left[..=last], &mut right[..=last]);
            right.copy_from_slice(c);
            split_line(left, right, 0, 1, last, 0.5);
            let mid = 0.5 * (lo + hi);
            isolate(left, lo, mid, depth + 1, roots)?;
            isolate(right, mid, hi, depth + 1, roots)
        }
    }
}

/// The one root in `(0, 1)` of the Bernstein polynomial `c`, whose ends differ in sign, by the
/// Illinois variant of regula falsi (Dowell & Jarratt 1971): bracketing, superlinear.
fn illinois(c: &[f64]) -> f64 {
    let eval = |t: f64| {
        let mut w = [0.0; D];
        let w = &mut w[..c.len()];
        w.copy_from_slice(c);
        for k in (1..c.len()).rev() {
            for i in 0..k {
                w[i] = w[i].lerp_to(w[i + 1], t);
            }
        }
        w[0]
    };
    let (mut a, mut b) = (0.0, 1.0);
    let (mut fa, mut fb) = (c[0], c[c.len() - 1]);
    let (mut side, mut prev) = (0, f64::NAN);
    for _ in 0..100 {
        let x = (a * fb - b * fa) / (fb - fa);
        let x = if x > a && x < b { x } else { 0.5 * (a + b) };
        if (x - prev).abs() <= 4.0 * f64::EPSILON || b - a <= 4.0 * f64::EPSILON {
            return x;
        }
        prev = x;
        let fx = eval(x);
        if fx == 0.0 {
            return x;
        }
        if (fx < 0.0) == (fa < 0.0) {
            (a, fa) = (x, fx);
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            (b, fb) = (x, fx);
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::geometry::subpatch::SubPatch;
    use crate::intersect::intersect_subpatch;
    use crate::math::Ray;

    /// A quarter of the unit cylinder about z, `x = cos`, `y = sin`, height `v`, as a rational
    /// quadratic in `u`, linear in `v`.
    fn quarter_cylinder() -> RationalPatch {
        let w = std::f64::consts::FRAC_1_SQRT_2;
        let ring = [DVec4::new(1.0, 0.0, 0.0, 1.0), DVec4::new(w, w, 0.0, w), DVec4::new(0.0, 1.0, 0.0, 1.0)];
        let cp = ring.iter().copied().chain(ring.iter().map(|h| *h + DVec4::new(0.0, 0.0, h.w, 0.0))).collect();
        RationalPatch::new([2, 1], cp).expect("valid")
    }

    fn whole(p: &RationalPatch) -> SubPatch {
        let c = p.corners().map(|c| c.as_vec3());
        SubPatch {
            patch: 0,
            u0: 0.0,
            u1: 1.0,
            v0: 0.0,
            v1: 1.0,
            cone_axis: glam::Vec3::Z,
            cone_sin: 2.0,
            corners: c,
            slack: 1.0,
        }
    }

    fn all_hits(p: &RationalPatch, ray: &Ray, general: bool) -> Option<Vec<PatchHit>> {
        let rp = RayPlanes::new(ray);
        let s = IntersectSettings { robust_only: general, ..Default::default() };
        let mut hits = Vec::new();
        let range = (ray.t_min, ray.t_max);
        if general {
            intersect_subpatch(p, 2.0, &whole(p), None, &rp, range, Query::All, None, None, &s, &mut |h| hits.push(h));
        } else if !intersect_ruled(p, 2.0, &whole(p), &rp, range, Query::All, None, None, &s, &mut |h| hits.push(h)) {
            return None;
        }
        hits.sort_by(|a, b| a.t.total_cmp(&b.t));
        Some(hits)
    }

    #[test]
    fn rays_meet_a_cylinder_where_the_closed_form_says() {
        let p = quarter_cylinder();
        let mut seed = 11u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut hit, mut twice) = (0, 0);
        for _ in 0..4000 {
            // From outside, towards a point near the quarter (some miss, some cross twice).
            let o = DVec3::new(3.0 * rnd() - 0.5, 3.0 * rnd() - 0.5, 2.0 * rnd() - 0.5) * 2.0;
            let target = DVec3::new(1.6 * rnd() - 0.3, 1.6 * rnd() - 0.3, 1.4 * rnd() - 0.2);
            let ray = Ray::new(o, target - o);
            let Some(hits) = all_hits(&p, &ray, false) else { continue };
            // x^2 + y^2 = 1 along the ray: a quadratic in t.
            let (dx, dy) = (ray.dir.x, ray.dir.y);
            let (a, b, c) = (dx * dx + dy * dy, 2.0 * (o.x * dx + o.y * dy), o.x * o.x + o.y * o.y - 1.0);
            let disc = b * b - 4.0 * a * c;
            let mut want: Vec<f64> = if disc > 0.0 {
                [(-b - disc.sqrt()) / (2.0 * a), (-b + disc.sqrt()) / (2.0 * a)]
                    .into_iter()
                    .filter(|&t| {
                        let q = ray.at(t);
                        t > 0.0 && q.x >= -1e-9 && q.y >= -1e-9 && (-1e-9..=1.0 + 1e-9).contains(&q.z)
                    })
                    .collect()
            } else {
                Vec::new()
            };
            want.sort_by(f64::total_cmp);
            // Rays through the quarter's edges within rounding may go either way.
            let near_edge = |t: f64| {
                let q = ray.at(t);
                q.x.abs() < 1e-6 || q.y.abs() < 1e-6 || q.z.abs() < 1e-6 || (q.z - 1.0).abs() < 1e-6
            };
            if want.iter().any(|&t| near_edge(t)) {
                continue;
            }
            assert_eq!(hits.len(), want.len(), "ray {ray:?}: {hits:?} vs {want:?}");
            for (h, t) in hits.iter().zip(&want) {
                assert!((h.t - t).abs() <= 1e-12 * t.max(1.0), "t {} vs {t}", h.t);
                assert!((h.point.truncate().length() - 1.0).abs() < 1e-13);
            }
            hit += usize::from(!want.is_empty());
            twice += usize::from(want.len() == 2);
        }
        assert!(hit > 1000 && twice > 20, "{hit} rays hit, {twice} twice: the test needs both");
    }

    #[test]
    fn the_ruled_path_agrees_with_the_general_intersector_on_random_ruled_nets() {
        let mut seed = 5u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut compared, mut deferred) = (0, 0);
        for case in 0..300 {
            // Degree 1..5 along the curve, uneven weights, ruled along v or along u.
            let d = 1 + case % 5;
            let mut cp = Vec::new();
            let along_u = case % 2 == 0;
            let (m, n) = if along_u { (d, 1) } else { (1, d) };
            for j in 0..=n {
                for i in 0..=m {
                    let w = 0.5 + rnd();
                    let (a, b) =
                        if along_u { (i as f64 / d as f64, j as f64) } else { (j as f64 / d as f64, i as f64) };
                    let p = DVec3::new(a + 0.2 * rnd(), b + 0.3 * rnd(), 0.8 * rnd() - 0.4 + 0.5 * (3.0 * a).sin());
                    cp.push((p * w).extend(w));
                }
            }
            let patch = RationalPatch::new([m, n], cp).expect("valid");
            for _ in 0..20 {
                let o = DVec3::new(rnd() * 3.0 - 1.0, rnd() * 3.0 - 1.0, 3.0 + rnd());
                let target = DVec3::new(rnd() * 1.4 - 0.2, rnd() * 1.4 - 0.2, rnd() - 0.5);
                let ray = Ray::new(o, target - o);
                let general = all_hits(&patch, &ray, true).expect("the general path always answers");
                let Some(ruled) = all_hits(&patch, &ray, false) else {
                    deferred += 1;
                    continue;
                };
                let edge = |h: &PatchHit| h.u.min(h.v).min(1.0 - h.u).min(1.0 - h.v) < 1e-6;
                if general.iter().chain(&ruled).any(edge) {
                    continue;
                }
                assert_eq!(ruled.len(), general.len(), "case {case}: {ruled:?} vs {general:?}");
                for (a, b) in ruled.iter().zip(&general) {
                    assert!((a.point - b.point).length() < 1e-9, "case {case}: {a:?} vs {b:?}");
                }
                compared += 1;
            }
        }
        assert!(compared > 5000 && deferred < 60, "{compared} compared, {deferred} deferred");
    }

    #[test]
    fn a_ray_along_the_rulings_is_left_to_the_general_intersector() {
        let p = quarter_cylinder();
        let w = std::f64::consts::FRAC_1_SQRT_2;
        // Down the cylinder's axis direction, on the surface and off it.
        for o in [DVec3::new(w, w, 3.0), DVec3::new(0.5, 0.5, 3.0)] {
            assert!(all_hits(&p, &Ray::new(o, -DVec3::Z), false).is_none());
        }
    }
}
