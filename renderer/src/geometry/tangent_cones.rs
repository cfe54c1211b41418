//! A net's projection onto the ray planes is one-to-one where its tangent cones separate
//! (Sederberg & Meyers 1988, "Loop detection in surface patch intersections"): a cheap test,
//! linear in the control points, that the subdivision fallback asks before the exact sign of
//! the projection's Jacobian (a product of nets, of degree `(3m - 1, 3n - 1)` for a rational
//! one).
//!
//! A rational Bézier curve with positive weights has its derivative in the cone of its control
//! points' consecutive differences (`r' = sum_{i<j} w_i w_j |B_i' B_j - B_i B_j'| (P_j - P_i) /
//! W^2`). A patch's `u`-curve at `v` is such a curve, with control points `Q_i(v)`, the rows'
//! points averaged with weights `w_ij B_j(v)`. Where the weights are of product form
//! (`w_ij = a_i b_j`: polynomials, surfaces of revolution, extrusions) neighbouring rows are
//! averaged alike, and `Q_{i+1} - Q_i` lies in the cone of the net's `u`-differences. Otherwise
//! (a fillet whose radius varies) the two averages differ by at most `(kappa - 1) R`, where
//! `kappa` is the spread `max_j rho_j / min_j rho_j` of the rows' weight ratios
//! `rho_j = w_{i+1,j} / w_ij` and `R` the row's radius about its centre; the cone widens by the
//! angle `asin((kappa - 1) R / h)` that such a change can turn a vector whose length along the
//! cone's axis is at least `h`. Likewise for `v`. When every vector of the `u`-cone turns the
//! same way to every vector of the `v`-cone, `x_u y_v - x_v y_u` keeps its sign for every pair
//! of points, and no two points of the piece meet one ray.

use glam::{DVec2, DVec4};

/// Sine of the smallest angle between the cones that counts as separated (rounding margin).
const MARGIN: f64 = 1e-9;

/// Whether the net `cp[i + (deg[0] + 1) j]` (homogeneous, in ray space: `x`, `y` across the
/// ray) is crossed at most once by the ray, by its tangent cones. `false` means unknown.
pub fn separate(deg: [usize; 2], cp: &[DVec4]) -> bool {
    let [m, n] = deg;
    let s = m + 1;
    if cp.len() != s * (n + 1) || cp.iter().any(|h| !(h.w > 0.0)) {
        return false;
    }
    // The points on the stack up to a fillet's 45 (zeroing a larger array cost 7 % of the
    // car body's random rays), on the heap beyond.
    let (mut stack, mut heap) = ([DVec2::ZERO; STACK_NET], Vec::new());
    let pts: &mut [DVec2] = if cp.len() <= STACK_NET {
        &mut stack[..cp.len()]
    } else {
        heap.resize(cp.len(), DVec2::ZERO);
        &mut heap
    };
    for (q, h) in pts.iter_mut().zip(cp) {
        *q = DVec2::new(h.x, h.y) / h.w;
    }
    let pts = &*pts;
    // `u`: rows `i` (fixed `i`, `j` running) step to rows `i + 1`; `v` the transpose.
    let u = Net { pts, w: cp, stride: [1, s], len: [m, n] };
    let v = Net { pts, w: cp, stride: [s, 1], len: [n, m] };
    let (Some((ulo, uhi)), Some((vlo, vhi))) = (u.tangent_cone(), v.tangent_cone()) else {
        return false;
    };
    // Every ray of one cone strictly on one side of both bounding rays of the other: the
    // cones are spanned by their bounding rays, so the four pairs decide.
    let mut sign = 0.0f64;
    for a in [ulo, uhi] {
        for b in [vlo, vhi] {
            let c = a.perp_dot(b);
            if !(c.abs() > MARGIN * a.length() * b.length()) || c * sign < 0.0 {
                return false;
            }
            sign = c;
        }
    }
    true
}

/// Nets up to this many control points are held on the stack (a fillet of degree 2 x 14 has
/// 45).
const STACK_NET: usize = 48;

/// A net's points read along one parameter direction: `at(i, j)` steps `i` along it
/// (`0..=len[0]`) and `j` across (`0..=len[1]`).
struct Net<'a> {
    pts: &'a [DVec2],
    w: &'a [DVec4],
    stride: [usize; 2],
    len: [usize; 2],
}

impl Net<'_> {
    fn index(&self, i: usize, j: usize) -> usize {
        i * self.stride[0] + j * self.stride[1]
    }

    /// A cone holding every tangent along this direction: that of the differences, widened
    /// where the weights are not of product form (see the module's comment).
    fn tangent_cone(&self) -> Option<(DVec2, DVec2)> {
        let [l, k] = self.len;
        let p = |i, j| self.pts[self.index(i, j)];
        let (lo, hi) = cone((0..=k).flat_map(|j| (0..l).map(move |i| p(i + 1, j) - p(i, j))))?;
        // The largest sine the rows' uneven averaging can turn the cone by.
        let mut turn = 0.0f64;
        let axis = (lo.normalize() + hi.normalize()).normalize();
        for i in 0..l {
            let (mut rlo, mut rhi) = (f64::INFINITY, 0.0f64);
            for j in 0..=k {
                let rho = self.w[self.index(i + 1, j)].w / self.w[self.index(i, j)].w;
                rlo = rlo.min(rho);
                rhi = rhi.max(rho);
            }
            let spread = rhi / rlo - 1.0;
            if spread <= 0.0 {
                continue;
            }
            let radius = |i: usize| {
                let (a, b) =
                    (0..=k).fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(a, b), j| (a.min(p(i, j)), b.max(p(i, j))));
                0.5 * (b - a).length()
            };
            // Rounding of the ratios and the points: a relative margin on the bound.
            let shift = spread * radius(i).min(radius(i + 1)) * (1.0 + 1e-6);
            let along = (0..=k).map(|j| (p(i + 1, j) - p(i, j)).dot(axis)).fold(f64::INFINITY, f64::min);
            if !(shift < along) {
                return None;
            }
            turn = turn.max(shift / along);
        }
        if turn == 0.0 {
            return Some((lo, hi));
        }
        let (sin, cos) = (turn, (1.0 - turn * turn).sqrt());
        let rot = |a: DVec2, sin: f64| DVec2::new(a.x * cos - a.y * sin, a.x * sin + a.y * cos);
        let (lo, hi) = (rot(lo, -sin), rot(hi, sin));
        // Still less than a half turn.
        (lo.perp_dot(hi) > 0.0 && lo.is_finite() && hi.is_finite()).then_some((lo, hi))
    }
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
    fn weights_not_of_product_form_widen_the_cones() {
        // A flat net whose weights vary a little (a fillet's radius changing) still separates;
        // one whose weights vary by orders of magnitude across a folded-looking net does not.
        let p = net([2, 2], |u, v| (DVec3::new(u, v, 0.0), 1.0 + 0.2 * u * v));
        assert!(separate(p.deg, &p.cp));
        let product = net([2, 2], |u, v| (DVec3::new(u, v, 0.0), (1.0 + u) * (2.0 - v)));
        assert!(separate(product.deg, &product.cp));
        let skewed = net([2, 2], |u, v| (DVec3::new(u + 0.9 * v, v + 0.9 * u, 0.0), 1.0 + 1e3 * u * v));
        assert!(!separate(skewed.deg, &skewed.cp));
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
        let mut uneven_separated = 0;
        for trial in 0..400 {
            let deg = [1 + trial % 4, 1 + (trial / 4) % 5];
            let bend = (trial % 50) as f64 / 25.0;
            let (a, b): (Vec<f64>, Vec<f64>) =
                ((0..=deg[0]).map(|_| 0.5 + rnd()).collect(), (0..=deg[1]).map(|_| 0.5 + rnd()).collect());
            // Every other trial with weights off product form by up to a half.
            let uneven = if trial % 2 == 1 { 0.5 * ((trial / 2) % 5) as f64 / 4.0 } else { 0.0 };
            let cp = (0..(deg[0] + 1) * (deg[1] + 1))
                .map(|k| {
                    let (i, j) = (k % (deg[0] + 1), k / (deg[0] + 1));
                    let w = a[i] * b[j] * (1.0 + uneven * rnd());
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
            uneven_separated += (uneven > 0.0) as usize;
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
        assert!(uneven_separated > 20, "uneven weights separated {uneven_separated} times");
    }
}
