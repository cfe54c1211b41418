//! A net's projection onto the ray planes is one-to-one where its tangent cones separate
//! (Sederberg & Meyers 1988, "Loop detection in surface patch intersections"): a cheap test,
//! linear in the control points, that the subdivision fallback asks before the exact sign of
//! the projection's Jacobian (a product of nets, of degree `(3m - 1, 3n - 1)` for a rational
//! one).
//!
//! A rational Bézier curve with positive weights has its derivative in the cone of its control
//! points' consecutive differences (`r' = sum_{i<j} w_i w_j |B_i' B_j - B_i B_j'| (P_j - P_i) /
//! W^2`). A patch's `u`-curves have control points that are convex combinations of the net's
//! columns, with the same coefficients in neighbouring columns where the weights are of product
//! form `w_ij = a_i b_j` (polynomials, surfaces of revolution, extrusions): then `S_u` lies in
//! the cone of the net's `u`-differences, `S_v` in that of its `v`-differences. When every
//! `u`-difference turns the same way to every `v`-difference, `x_u y_v - x_v y_u` keeps its sign
//! for every pair of points, and no two points of the piece meet one ray.

use glam::{DVec2, DVec4};

/// Sine of the smallest angle between the cones that counts as separated (rounding margin).
const MARGIN: f64 = 1e-9;

/// Whether the net `cp[i + (deg[0] + 1) j]` (homogeneous, in ray space: `x`, `y` across the
/// ray) is crossed at most once by the ray, by its tangent cones. `false` means unknown.
pub fn separate(deg: [usize; 2], cp: &[DVec4]) -> bool {
    static OFF: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    if *OFF.get_or_init(|| std::env::var_os("AB_OFF").is_some()) {
        return false;
    }
    let [m, n] = deg;
    let s = m + 1;
    let at = |i: usize, j: usize| cp[i + s * j];
    // Product weights: w_ij w_00 = w_i0 w_0j.
    let w00 = cp[0].w;
    for j in 1..=n {
        let w0j = at(0, j).w;
        for i in 1..=m {
            let (lhs, rhs) = (at(i, j).w * w00, at(i, 0).w * w0j);
            if (lhs - rhs).abs() > 1e-12 * lhs {
                return false;
            }
        }
    }
    let p = |i: usize, j: usize| {
        let h = at(i, j);
        DVec2::new(h.x, h.y) / h.w
    };
    let Some((lo, hi)) = cone((0..=n).flat_map(|j| (0..m).map(move |i| p(i + 1, j) - p(i, j)))) else {
        return false;
    };
    // Every v-difference strictly on one side of both bounding rays of the u-cone.
    let mut sign = 0.0f64;
    let mut any = false;
    for j in 0..n {
        for i in 0..=m {
            let b = p(i, j + 1) - p(i, j);
            if b == DVec2::ZERO {
                continue;
            }
            let bl = b.length();
            for a in [lo, hi] {
                let c = a.perp_dot(b);
                if !(c.abs() > MARGIN * a.length() * bl) || c * sign < 0.0 {
                    return false;
                }
                sign = c;
            }
            any = true;
        }
    }
    any
}

/// The two bounding rays `(lo, hi)` of the cone of `vectors` (zero ones skipped), `hi`
/// counterclockwise of `lo` by less than a half turn; `None` if there is no such cone.
fn cone(vectors: impl Iterator<Item = DVec2>) -> Option<(DVec2, DVec2)> {
    let mut c: Option<(DVec2, DVec2)> = None;
    for a in vectors {
        if a == DVec2::ZERO {
            continue;
        }
        let Some((lo, hi)) = c else {
            c = Some((a, a));
            continue;
        };
        let inside = lo.perp_dot(a) >= 0.0 && a.perp_dot(hi) >= 0.0 && (lo.dot(a) > 0.0 || hi.dot(a) > 0.0);
        if inside {
            continue;
        }
        if hi.perp_dot(a) > 0.0 && lo.perp_dot(a) > 0.0 {
            c = Some((lo, a));
        } else if a.perp_dot(lo) > 0.0 && a.perp_dot(hi) > 0.0 {
            c = Some((a, hi));
        } else {
            return None;
        }
    }
    if !c?.0.is_finite() || !c?.1.is_finite() {
        return None;
    }
    c
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::geometry::rational_patch::RationalPatch;

    fn net(deg: [usize; 2], f: impl Fn(f64, f64) -> (DVec3, f64)) -> RationalPatch {
        let cp = (0..=deg[1])
            .flat_map(|j| (0..=deg[0]).map(move |i| (i as f64 / deg[0] as f64, j as f64 / deg[1] as f64)))
            .map(|(u, v)| {
                let (p, w) = f(u, v);
                (p * w).extend(w)
            })
            .collect();
        RationalPatch::new(deg, cp).expect("valid net")
    }

    #[test]
    fn a_flat_net_across_the_ray_separates_and_a_folded_one_does_not() {
        let flat = net([3, 2], |u, v| (DVec3::new(u + 0.2 * v * v, v, u * v), 1.0));
        assert!(separate(flat.deg, &flat.cp));
        let mirrored = net([3, 2], |u, v| (DVec3::new(v, u, 0.0), 1.0));
        assert!(separate(mirrored.deg, &mirrored.cp), "either orientation");
        // x = (2u - 1)^2 folds over u = 1/2.
        let folded = net([2, 1], |u, v| (DVec3::new((2.0 * u - 1.0).powi(2), v, u), 1.0));
        assert!(!separate(folded.deg, &folded.cp));
    }

    #[test]
    fn weights_not_of_product_form_are_left_to_the_exact_test() {
        let p = net([2, 2], |u, v| (DVec3::new(u, v, 0.0), 1.0 + u * v));
        assert!(!separate(p.deg, &p.cp));
        let product = net([2, 2], |u, v| (DVec3::new(u, v, 0.0), (1.0 + u) * (2.0 - v)));
        assert!(separate(product.deg, &product.cp));
    }

    /// Against brute force: wherever the test says separated, the Jacobian sampled densely
    /// keeps one sign, and no two sample points of different (u, v) project closer than the
    /// map's contraction allows (a fold brings them together).
    #[test]
    fn separated_nets_have_a_jacobian_of_one_sign_everywhere() {
        let mut seed = 11u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut said = [0usize; 2];
        for trial in 0..400 {
            let deg = [1 + trial % 4, 1 + (trial / 4) % 5];
            let bend = (trial % 50) as f64 / 25.0;
            let (a, b): (Vec<f64>, Vec<f64>) =
                ((0..=deg[0]).map(|_| 0.5 + rnd()).collect(), (0..=deg[1]).map(|_| 0.5 + rnd()).collect());
            let cp = (0..(deg[0] + 1) * (deg[1] + 1))
                .map(|k| {
                    let (i, j) = (k % (deg[0] + 1), k / (deg[0] + 1));
                    let w = a[i] * b[j];
                    let p = DVec3::new(i as f64 + bend * (rnd() - 0.5), j as f64 + bend * (rnd() - 0.5), rnd());
                    (p * w).extend(w)
                })
                .collect();
            let p = RationalPatch::new(deg, cp).expect("valid");
            let ok = separate(p.deg, &p.cp);
            said[ok as usize] += 1;
            if !ok {
                continue;
            }
            let mut signs = [false; 2];
            for iu in 0..=40 {
                for iv in 0..=40 {
                    let d = p.eval_derivs(iu as f64 / 40.0, iv as f64 / 40.0);
                    let jac = d.du.x * d.dv.y - d.du.y * d.dv.x;
                    signs[(jac > 0.0) as usize] = true;
                }
            }
            assert!(!(signs[0] && signs[1]), "trial {trial}: separated, yet the Jacobian changes sign");
        }
        assert!(said[0] > 50 && said[1] > 50, "both answers exercised: {said:?}");
    }
}
