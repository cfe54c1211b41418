//! Rational Bézier patches of any degree up to [`MAX_DEGREE`]: the exact Bézier pieces of a
//! NURBS surface (Piegl & Tiller, "The NURBS Book", 5.3: knot insertion to full multiplicity),
//! evaluated with exact derivatives, subdivided by de Casteljau's algorithm on the homogeneous
//! control net, bounded by the projected control points (weights > 0: every point is a convex
//! combination of them).
//!
//! Over 600 lines because every operation on the net (evaluation, derivatives, subdivision,
//! bounds) has a general path and an unrolled one for each degree up to 3, kept side by side
//! so that they stay the same algorithm.

use glam::{DVec3, DVec4};
use wide::f64x4;

use crate::geometry::bernstein::{bernstein, bernstein_derivs, one_sign, restrict_grid, split_grid};
use crate::geometry::bezier_patch::SurfacePoint;
use crate::math::Aabb;

/// The highest degree in either direction (OpenCASCADE's `Geom_BSplineSurface::MaxDegree`).
pub const MAX_DEGREE: usize = 25;
const N: usize = MAX_DEGREE + 1;

/// `S(u, v) = sum B_i(u) B_j(v) H_ij` projected, `H_ij = (w x, w y, w z, w)`, over `[0, 1]^2`;
/// `cp[i + (deg[0] + 1) j]`, a row running along `u`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "crate::codec::RationalNet")]
pub struct RationalPatch {
    pub deg: [usize; 2],
    pub cp: Vec<DVec4>,
}

/// Why control points do not make a [`RationalPatch`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RationalPatchError {
    #[error("degree {0} x {1}: each must be 1 to {MAX_DEGREE}")]
    Degree(usize, usize),
    #[error("{got} control points for degree {0} x {1}: need {need}", .deg[0], .deg[1])]
    Count { deg: [usize; 2], got: usize, need: usize },
    #[error("control point {index} has weight {weight}: weights must be positive and finite")]
    Weight { index: usize, weight: f64 },
    #[error("control point {index} is not finite")]
    NonFinite { index: usize },
}

/// Dispatches on a degree: `$fixed::<M, N>` unrolled for each degree up to 3 x 3 (the conics
/// and cubics of CAD data), `$any` above.
macro_rules! by_degree {
    ($deg:expr, $($fixed:ident)::+, $any:expr, $($arg:expr),*) => {
        match $deg {
            [1, 1] => $($fixed)::+::<1, 1>($($arg),*),
            [2, 1] => $($fixed)::+::<2, 1>($($arg),*),
            [1, 2] => $($fixed)::+::<1, 2>($($arg),*),
            [2, 2] => $($fixed)::+::<2, 2>($($arg),*),
            [3, 1] => $($fixed)::+::<3, 1>($($arg),*),
            [1, 3] => $($fixed)::+::<1, 3>($($arg),*),
            [3, 2] => $($fixed)::+::<3, 2>($($arg),*),
            [2, 3] => $($fixed)::+::<2, 3>($($arg),*),
            [3, 3] => $($fixed)::+::<3, 3>($($arg),*),
            _ => $any,
        }
    };
}
pub(crate) use by_degree;

#[inline]
fn project(h: DVec4) -> DVec3 {
    h.truncate() / h.w
}

/// `S` from the net (rows of `m + 1` points) and the bases along `u` and `v`.
#[inline(always)]
fn sum_point(cp: &[DVec4], m: usize, bu: &[f64], bv: &[f64]) -> DVec3 {
    let mut h = f64x4::ZERO;
    for (row, &b) in cp.chunks_exact(m + 1).zip(bv) {
        let mut c = f64x4::ZERO;
        for (p, &a) in row.iter().zip(bu) {
            c = f64x4::from_array(p.to_array()).mul_add(f64x4::splat(a), c);
        }
        h = c.mul_add(f64x4::splat(b), h);
    }
    project(DVec4::from_array(h.to_array()))
}

/// `S`, `S_u`, `S_v` from the net (rows of `m + 1` points) and the bases along `u` and `v`:
/// the homogeneous sums, each point one 4-lane fused multiply-add, then the quotient rule.
#[inline(always)]
fn sum_derivs(cp: &[DVec4], m: usize, bu: &[f64], du: &[f64], bv: &[f64], dv: &[f64]) -> SurfacePoint {
    let zero = f64x4::ZERO;
    let (mut h, mut hu, mut hv) = (zero, zero, zero);
    for ((row, &b), &d) in cp.chunks_exact(m + 1).zip(bv).zip(dv) {
        let (mut c, mut cu) = (zero, zero);
        for ((p, &bi), &di) in row.iter().zip(bu).zip(du) {
            let p = f64x4::from_array(p.to_array());
            c = p.mul_add(f64x4::splat(bi), c);
            cu = p.mul_add(f64x4::splat(di), cu);
        }
        h = c.mul_add(f64x4::splat(b), h);
        hv = c.mul_add(f64x4::splat(d), hv);
        hu = cu.mul_add(f64x4::splat(b), hu);
    }
    let (h, hu, hv) =
        (DVec4::from_array(h.to_array()), DVec4::from_array(hu.to_array()), DVec4::from_array(hv.to_array()));
    let p = project(h);
    let iw = 1.0 / h.w;
    SurfacePoint { p, du: (hu.truncate() - p * hu.w) * iw, dv: (hv.truncate() - p * hv.w) * iw }
}

impl RationalPatch {
    /// Checks degree, count, weights and finiteness.
    pub fn new(deg: [usize; 2], cp: Vec<DVec4>) -> Result<Self, RationalPatchError> {
        if !(1..=MAX_DEGREE).contains(&deg[0]) || !(1..=MAX_DEGREE).contains(&deg[1]) {
            return Err(RationalPatchError::Degree(deg[0], deg[1]));
        }
        let need = (deg[0] + 1) * (deg[1] + 1);
        if cp.len() != need {
            return Err(RationalPatchError::Count { deg, got: cp.len(), need });
        }
        for (index, h) in cp.iter().enumerate() {
            if !(h.w > 0.0 && h.w.is_finite()) {
                return Err(RationalPatchError::Weight { index, weight: h.w });
            }
            if !h.is_finite() || !project(*h).is_finite() {
                return Err(RationalPatchError::NonFinite { index });
            }
        }
        Ok(Self { deg, cp })
    }

    /// A polynomial patch (all weights 1) from its control points.
    pub fn polynomial(deg: [usize; 2], points: &[DVec3]) -> Result<Self, RationalPatchError> {
        Self::new(deg, points.iter().map(|p| p.extend(1.0)).collect())
    }

    #[inline]
    fn stride(&self) -> usize {
        self.deg[0] + 1
    }

    /// Whether any weight differs from the first.
    pub fn is_rational(&self) -> bool {
        let w = self.cp[0].w;
        self.cp.iter().any(|h| h.w != w)
    }

    pub fn is_finite(&self) -> bool {
        self.cp.iter().all(|h| h.is_finite() && h.w > 0.0 && project(*h).is_finite())
    }

    /// The control points `H_ij / w_ij`.
    pub fn points(&self) -> impl Iterator<Item = DVec3> + '_ {
        self.cp.iter().map(|h| project(*h))
    }

    #[inline]
    pub fn point(&self, i: usize, j: usize) -> DVec3 {
        project(self.cp[i + self.stride() * j])
    }

    /// Bounds of the control points, which contain the patch.
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.points())
    }

    /// `S(u, v)`, `S_u`, `S_v` from the homogeneous `H`, `H_u`, `H_v` (quotient rule).
    #[inline]
    pub fn eval_derivs(&self, u: f64, v: f64) -> SurfacePoint {
        by_degree!(self.deg, Self::eval_derivs_fixed, self.eval_derivs_any(u, v), &self.cp, u, v)
    }

    #[inline]
    fn eval_derivs_any(&self, u: f64, v: f64) -> SurfacePoint {
        // Basis arrays just long enough for the degree (no work on unused entries).
        match self.deg[0].max(self.deg[1]) {
            0..=7 => self.eval_derivs_with::<8>(u, v),
            8..=15 => self.eval_derivs_with::<16>(u, v),
            _ => self.eval_derivs_with::<N>(u, v),
        }
    }

    /// Unrolled for a fixed degree.
    #[inline(always)]
    pub(crate) fn eval_derivs_fixed<const M: usize, const NV: usize>(cp: &[DVec4], u: f64, v: f64) -> SurfacePoint {
        let (mut bu, mut du, mut bv, mut dv) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
        bernstein_derivs(M, u, &mut bu, &mut du);
        bernstein_derivs(NV, v, &mut bv, &mut dv);
        sum_derivs(&cp[..(M + 1) * (NV + 1)], M, &bu, &du, &bv, &dv)
    }

    #[inline]
    fn eval_derivs_with<const K: usize>(&self, u: f64, v: f64) -> SurfacePoint {
        let [m, n] = self.deg;
        let (mut bu, mut du, mut bv, mut dv) = ([0.0; K], [0.0; K], [0.0; K], [0.0; K]);
        bernstein_derivs(m, u, &mut bu, &mut du);
        bernstein_derivs(n, v, &mut bv, &mut dv);
        sum_derivs(&self.cp, m, &bu, &du, &bv, &dv)
    }

    #[inline]
    pub fn eval(&self, u: f64, v: f64) -> DVec3 {
        by_degree!(self.deg, Self::eval_fixed, self.eval_any(u, v), &self.cp, u, v)
    }

    #[inline(always)]
    pub(crate) fn eval_fixed<const M: usize, const NV: usize>(cp: &[DVec4], u: f64, v: f64) -> DVec3 {
        let (mut bu, mut bv) = ([0.0; 4], [0.0; 4]);
        bernstein(M, u, &mut bu);
        bernstein(NV, v, &mut bv);
        sum_point(&cp[..(M + 1) * (NV + 1)], M, &bu, &bv)
    }

    #[inline]
    fn eval_any(&self, u: f64, v: f64) -> DVec3 {
        match self.deg[0].max(self.deg[1]) {
            0..=7 => self.eval_with::<8>(u, v),
            8..=15 => self.eval_with::<16>(u, v),
            _ => self.eval_with::<N>(u, v),
        }
    }

    #[inline]
    fn eval_with<const K: usize>(&self, u: f64, v: f64) -> DVec3 {
        let [m, n] = self.deg;
        let (mut bu, mut bv) = ([0.0; K], [0.0; K]);
        bernstein(m, u, &mut bu);
        bernstein(n, v, &mut bv);
        sum_point(&self.cp, m, &bu, &bv)
    }

    /// The unit normal `Su x Sv`; where the surface is degenerate (a pole, a collapsed edge),
    /// the normal at a point nudged towards the patch centre.
    pub fn normal(&self, u: f64, v: f64) -> Option<DVec3> {
        crate::geometry::bezier_patch::regular_normal(|u, v| self.eval_derivs(u, v), u, v)
    }

    /// The patch restricted to `[u0, u1] x [v0, v1]`, reparametrised over `[0, 1]^2`.
    pub fn restrict(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> RationalPatch {
        let mut cp = self.cp.clone();
        restrict_grid(&mut cp, self.deg, u0, u1, v0, v1);
        RationalPatch { deg: self.deg, cp }
    }

    pub fn split_u(&self, t: f64) -> (RationalPatch, RationalPatch) {
        self.split(t, true)
    }

    pub fn split_v(&self, t: f64) -> (RationalPatch, RationalPatch) {
        self.split(t, false)
    }

    fn split(&self, t: f64, along_u: bool) -> (RationalPatch, RationalPatch) {
        let (a, b) = split_grid(&self.cp, self.deg, t, along_u);
        (RationalPatch { deg: self.deg, cp: a }, RationalPatch { deg: self.deg, cp: b })
    }

    /// The corners `S(0, 0), S(1, 0), S(1, 1), S(0, 1)` (interpolated by the net).
    pub fn corners(&self) -> [DVec3; 4] {
        let [m, n] = self.deg;
        [self.point(0, 0), self.point(m, 0), self.point(m, n), self.point(0, n)]
    }

    /// The patch with every control point mapped by the affine `f` (weights kept).
    pub fn map_points(&self, f: impl Fn(DVec3) -> DVec3) -> RationalPatch {
        let cp = self.cp.iter().map(|h| (f(project(*h)) * h.w).extend(h.w)).collect();
        RationalPatch { deg: self.deg, cp }
    }

    /// The boundary curves in order around the patch (`v = 0` along `u`, `u = 1`, `v = 1`
    /// backwards, `u = 0` backwards), homogeneous.
    pub fn boundary(&self) -> [Vec<DVec4>; 4] {
        let [m, n] = self.deg;
        let s = m + 1;
        [
            (0..=m).map(|i| self.cp[i]).collect(),
            (0..=n).map(|j| self.cp[m + s * j]).collect(),
            (0..=m).rev().map(|i| self.cp[i + s * n]).collect(),
            (0..=n).rev().map(|j| self.cp[s * j]).collect(),
        ]
    }

    /// The Bézier coefficients, of degree `(3m - 1, 3n - 1)`, of `W^3 (Su x Sv) / (m n)`:
    /// with `H = (X, W)`, `W^3 Su x Sv = W (Xu x Xv) + Wu (Xv x X) + Wv (X x Xu)`, trilinear
    /// in `(H, Hu, Hv)`. `W > 0`, so these span a cone containing every normal direction.
    pub fn normal_coefficients(&self) -> (Vec<DVec3>, [usize; 2]) {
        // The pair (Hu, Hv) = ((Bu, beta), (Bv, gamma)) as M = Bu x Bv and K = gamma Bu - beta
        // Bv; then with H = (A, alpha), T = alpha M + A x K.
        let mut scratch = Scratch::default();
        let deg = self.trilinear_products(
            |a, b| {
                let (ba, bb) = (a.truncate(), b.truncate());
                let (m, k) = (ba.cross(bb), ba * b.w - bb * a.w);
                [m.x, m.y, m.z, k.x, k.y, k.z]
            },
            |h, mk| (DVec3::from_slice(&mk[..3]) * h.w + h.truncate().cross(DVec3::from_slice(&mk[3..]))).to_array(),
            &mut scratch,
            true,
        );
        (scratch.out.into_iter().map(DVec3::from_array).collect(), deg)
    }

    /// Whether the `z` component alone of [`Self::normal_coefficients`] has one sign (for a
    /// patch in ray space: the Jacobian of its projection onto the ray planes, up to a
    /// positive factor). The subdivision fallback asks this of every piece it visits: unrolled
    /// on stack arrays up to degree 3, above that [`Self::trilinear_products`] for the one
    /// component on per-thread scratch space.
    pub fn jacobian_has_one_sign(&self) -> bool {
        by_degree!(self.deg, jacobian_one_sign_fixed, self.jacobian_one_sign_any(), &self.cp)
    }

    fn jacobian_one_sign_any(&self) -> bool {
        thread_local! {
            static SCRATCH: std::cell::RefCell<Scratch<3, 1>> = std::cell::RefCell::new(Scratch::default());
        }
        SCRATCH.with_borrow_mut(|scratch| {
            self.trilinear_products(
                |a, b| [a.x * b.y - a.y * b.x, a.x * b.w - b.x * a.w, a.y * b.w - b.y * a.w],
                |h, mk| [mk[0] * h.w + h.x * mk[2] - h.y * mk[1]],
                scratch,
                false,
            );
            one_sign(scratch.out.iter().map(|[z]| *z))
        })
    }

    /// Bézier coefficients of `combine(H, pair(Hu / m, Hv / n))` for `pair` bilinear and
    /// `combine` bilinear in `(H, pair)`: products of Bernstein polynomials, computed in the
    /// scaled basis `C(n, i) t^i (1 - t)^(n - i)`, where a product is a convolution.
    /// `mk` is scratch space; the coefficients go to `out`.
    fn trilinear_products<const A: usize, const B: usize>(
        &self,
        pair: impl Fn(DVec4, DVec4) -> [f64; A],
        combine: impl Fn(DVec4, &[f64; A]) -> [f64; B],
        scratch: &mut Scratch<A, B>,
        rescale: bool,
    ) -> [usize; 2] {
        let [m, n] = self.deg;
        let s = m + 1;
        let b = binomials();
        // The scaled nets of Hu / m (degree (m - 1, n)), Hv / n (degree (m, n - 1)) and H.
        let Scratch { nets, mk, out } = scratch;
        nets.clear();
        nets.extend(
            (0..=n)
                .flat_map(|j| (0..m).map(move |i| (i, j)))
                .map(|(i, j)| (self.cp[i + 1 + s * j] - self.cp[i + s * j]) * (b[m - 1][i] * b[n][j])),
        );
        nets.extend(
            (0..n)
                .flat_map(|j| (0..=m).map(move |i| (i, j)))
                .map(|(i, j)| (self.cp[i + s * (j + 1)] - self.cp[i + s * j]) * (b[m][i] * b[n - 1][j])),
        );
        nets.extend(
            (0..=n).flat_map(|j| (0..=m).map(move |i| (i, j))).map(|(i, j)| self.cp[i + s * j] * (b[m][i] * b[n][j])),
        );
        let (hu, rest) = nets.split_at(m * (n + 1));
        let (hv, h) = rest.split_at((m + 1) * n);
        // The pair: degree (2m - 1, 2n - 1).
        let (pm, pn) = (2 * m - 1, 2 * n - 1);
        mk.clear();
        mk.resize((pm + 1) * (pn + 1), [0.0; A]);
        for j1 in 0..=n {
            for i1 in 0..m {
                let a = hu[i1 + m * j1];
                for j2 in 0..n {
                    let row = &mut mk[(pm + 1) * (j1 + j2) + i1..];
                    for (e, bh) in row.iter_mut().zip(&hv[(m + 1) * j2..(m + 1) * (j2 + 1)]) {
                        for (x, y) in e.iter_mut().zip(pair(a, *bh)) {
                            *x += y;
                        }
                    }
                }
            }
        }
        // With H: degree (3m - 1, 3n - 1).
        let (qm, qn) = (3 * m - 1, 3 * n - 1);
        out.clear();
        out.resize((qm + 1) * (qn + 1), [0.0; B]);
        for j1 in 0..=n {
            for i1 in 0..=m {
                let hh = h[i1 + s * j1];
                for j2 in 0..=pn {
                    let row = &mut out[(qm + 1) * (j1 + j2) + i1..];
                    for (o, e) in row.iter_mut().zip(&mk[(pm + 1) * j2..(pm + 1) * (j2 + 1)]) {
                        for (x, y) in o.iter_mut().zip(combine(hh, e)) {
                            *x += y;
                        }
                    }
                }
            }
        }
        // Back from the scaled basis (positive factors: signs and cones need not).
        if rescale {
            for (k, o) in out.iter_mut().enumerate() {
                let f = 1.0 / (b[qm][k % (qm + 1)] * b[qn][k / (qm + 1)]);
                o.iter_mut().for_each(|x| *x *= f);
            }
        }
        [qm, qn]
    }
}

/// [`RationalPatch::jacobian_has_one_sign`] for a degree of at most 3 each way, on stack
/// arrays with every loop bound known (unrolled).
#[inline(always)]
pub(crate) fn jacobian_one_sign_fixed<const M: usize, const NV: usize>(cp: &[DVec4]) -> bool {
    let s = M + 1;
    let cp = &cp[..s * (NV + 1)];
    let b = binomials();
    let at = |i: usize, j: usize| cp[i + s * j];
    let (mut hu, mut hv, mut h) = ([DVec4::ZERO; 12], [DVec4::ZERO; 12], [DVec4::ZERO; 16]);
    for j in 0..=NV {
        for i in 0..M {
            hu[i + M * j] = (at(i + 1, j) - at(i, j)) * (b[M - 1][i] * b[NV][j]);
        }
    }
    for j in 0..NV {
        for i in 0..=M {
            hv[i + s * j] = (at(i, j + 1) - at(i, j)) * (b[M][i] * b[NV - 1][j]);
        }
    }
    for j in 0..=NV {
        for i in 0..=M {
            h[i + s * j] = at(i, j) * (b[M][i] * b[NV][j]);
        }
    }
    let pw = 2 * M;
    let (mut p0, mut p1, mut p2) = ([0.0; 36], [0.0; 36], [0.0; 36]);
    for j1 in 0..=NV {
        for i1 in 0..M {
            let a = hu[i1 + M * j1];
            for j2 in 0..NV {
                for i2 in 0..s {
                    let (bb, k) = (hv[i2 + s * j2], i1 + i2 + pw * (j1 + j2));
                    p0[k] += a.x * bb.y - a.y * bb.x;
                    p1[k] += a.x * bb.w - bb.x * a.w;
                    p2[k] += a.y * bb.w - bb.y * a.w;
                }
            }
        }
    }
    let ow = 3 * M;
    let mut out = [0.0; 81];
    for j1 in 0..=NV {
        for i1 in 0..=M {
            let hh = h[i1 + s * j1];
            for j2 in 0..2 * NV {
                for i2 in 0..pw {
                    let (q, k) = (i2 + pw * j2, i1 + i2 + ow * (j1 + j2));
                    out[k] += p0[q] * hh.w + hh.x * p2[q] - hh.y * p1[q];
                }
            }
        }
    }
    one_sign(out[..ow * 3 * NV].iter().copied())
}

/// Working space of [`RationalPatch::trilinear_products`].
#[derive(Default)]
struct Scratch<const A: usize, const B: usize> {
    nets: Vec<DVec4>,
    mk: Vec<[f64; A]>,
    out: Vec<[f64; B]>,
}

/// Binomial coefficients `C(n, k)` for `n` up to `3 * MAX_DEGREE`.
pub fn binomials() -> &'static [[f64; 3 * N]; 3 * N] {
    static TABLE: std::sync::OnceLock<Box<[[f64; 3 * N]; 3 * N]>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = Box::new([[0.0; 3 * N]; 3 * N]);
        for n in 0..3 * N {
            t[n][0] = 1.0;
            for k in 1..=n {
                t[n][k] = t[n - 1][k - 1] + if k < n { t[n - 1][k] } else { 0.0 };
            }
        }
        t
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A quarter of a cylinder of radius 1 and height 2 (exact rational quadratic arcs in u).
    fn quarter_cylinder() -> RationalPatch {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let arc = [DVec4::new(1.0, 0.0, 0.0, 1.0), DVec4::new(h, h, 0.0, h), DVec4::new(0.0, 1.0, 0.0, 1.0)];
        let cp = (0..2).flat_map(|j| arc.map(|a| DVec4::new(a.x, a.y, 2.0 * j as f64 * a.w, a.w))).collect();
        RationalPatch::new([2, 1], cp).expect("valid")
    }

    #[test]
    fn a_rational_quadratic_is_an_exact_circle_with_exact_derivatives() {
        let p = quarter_cylinder();
        let h = 1e-6;
        for &(u, v) in &[(0.0, 0.0), (0.3, 0.2), (0.5, 0.5), (0.9, 1.0)] {
            let q = p.eval(u, v);
            assert!((q.truncate().length() - 1.0).abs() < 1e-15, "radius at {u},{v}");
            let sp = p.eval_derivs(u, v);
            assert!((sp.p - q).length() < 1e-15);
            let fu =
                (p.eval((u + h).min(1.0), v) - p.eval((u - h).max(0.0), v)) / ((u + h).min(1.0) - (u - h).max(0.0));
            let fv =
                (p.eval(u, (v + h).min(1.0)) - p.eval(u, (v - h).max(0.0))) / ((v + h).min(1.0) - (v - h).max(0.0));
            assert!((sp.du - fu).length() < 1e-6 * sp.du.length(), "du at {u},{v}: {} vs {fu}", sp.du);
            assert!((sp.dv - fv).length() < 1e-6, "dv at {u},{v}");
            let n = p.normal(u, v).expect("regular");
            assert!((n - q.truncate().extend(0.0).normalize()).length() < 1e-12, "outward normal {n}");
        }
    }

    #[test]
    fn restriction_and_split_reproduce_the_surface() {
        let p = quarter_cylinder();
        let r = p.restrict(0.2, 0.7, 0.1, 0.4);
        let (l, rr) = p.split_u(0.6);
        for &(s, t) in &[(0.0, 0.0), (0.3, 0.8), (1.0, 1.0), (0.5, 0.25)] {
            assert!((r.eval(s, t) - p.eval(0.2 + 0.5 * s, 0.1 + 0.3 * t)).length() < 1e-14);
            assert!((l.eval(s, t) - p.eval(0.6 * s, t)).length() < 1e-14);
            assert!((rr.eval(s, t) - p.eval(0.6 + 0.4 * s, t)).length() < 1e-14);
        }
        // A 4 x 6 net with uneven weights: both halves of one de Casteljau pass are the
        // restrictions to each half, in either direction.
        let cp = (0..35)
            .map(|k| {
                let (i, j) = ((k % 5) as f64, (k / 5) as f64);
                let w = 1.0 + 0.5 * (i * 0.9 + j * 1.7).sin().abs();
                (DVec3::new(i, j, (i * j).cos()) * w).extend(w)
            })
            .collect();
        let q = RationalPatch::new([4, 6], cp).expect("valid");
        for (t, along_u) in [(0.3, true), (0.55, false)] {
            let (a, b) = if along_u { q.split_u(t) } else { q.split_v(t) };
            let (ra, rb) = if along_u {
                (q.restrict(0.0, t, 0.0, 1.0), q.restrict(t, 1.0, 0.0, 1.0))
            } else {
                (q.restrict(0.0, 1.0, 0.0, t), q.restrict(0.0, 1.0, t, 1.0))
            };
            for (x, y) in a.cp.iter().chain(&b.cp).zip(ra.cp.iter().chain(&rb.cp)) {
                assert!((*x - *y).length() < 1e-14, "{x} vs {y}");
            }
        }
    }

    #[test]
    fn normal_coefficients_bound_the_normals() {
        // A wavy rational bicubic.
        let cp = (0..16)
            .map(|k| {
                let (i, j) = ((k % 4) as f64, (k / 4) as f64);
                let w = 1.0 + 0.4 * ((i * 1.3 + j * 0.7).sin());
                (DVec3::new(i, j, 0.3 * (i * 2.0).sin() * j) * w).extend(w)
            })
            .collect();
        let p = RationalPatch::new([3, 3], cp).expect("valid");
        let (c, [qm, qn]) = p.normal_coefficients();
        assert_eq!((qm, qn), (8, 8));
        // The coefficients evaluate to W^3 Su x Sv exactly.
        for &(u, v) in &[(0.1, 0.2), (0.5, 0.5), (0.9, 0.7)] {
            let (mut bu, mut bv) = ([0.0; N], [0.0; N]);
            bernstein(qm, u, &mut bu);
            bernstein(qn, v, &mut bv);
            let mut s = DVec3::ZERO;
            for j in 0..=qn {
                for i in 0..=qm {
                    s += c[i + (qm + 1) * j] * bu[i] * bv[j];
                }
            }
            let sp = p.eval_derivs(u, v);
            let w = {
                let (mut au, mut av) = ([0.0; N], [0.0; N]);
                bernstein(3, u, &mut au);
                bernstein(3, v, &mut av);
                (0..16).map(|k| p.cp[k].w * au[k % 4] * av[k / 4]).sum::<f64>()
            };
            // Hu and Hv were taken without their factors m and n.
            let want = sp.du.cross(sp.dv) * w.powi(3) / 9.0; // m n = 9
            assert!((s - want).length() < 1e-12 * want.length(), "{s} vs {want}");
        }
    }

    #[test]
    fn the_unrolled_jacobian_test_agrees_with_the_general_one() {
        // Random nets of every degree up to 3 x 3 in ray space, many near the fold (signs mixed).
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut agree = [0usize; 2];
        for m in 1..=3 {
            for n in 1..=3 {
                for trial in 0..200 {
                    let bend = trial as f64 / 100.0;
                    let cp = (0..(m + 1) * (n + 1))
                        .map(|k| {
                            let (i, j) = ((k % (m + 1)) as f64, (k / (m + 1)) as f64);
                            let w = 0.5 + rnd();
                            let p = DVec3::new(i + bend * (rnd() - 0.5) * 3.0, j + bend * (rnd() - 0.5) * 3.0, rnd());
                            (p * w).extend(w)
                        })
                        .collect();
                    let p = RationalPatch::new([m, n], cp).expect("valid");
                    let fixed = p.jacobian_has_one_sign();
                    assert_eq!(fixed, p.jacobian_one_sign_any(), "degree {m} x {n}, trial {trial}");
                    agree[fixed as usize] += 1;
                }
            }
        }
        assert!(agree[0] > 100 && agree[1] > 100, "both answers exercised: {agree:?}");
    }

    #[test]
    fn bad_nets_are_refused() {
        let ok = |w: f64| RationalPatch::new([1, 1], vec![DVec4::new(0.0, 0.0, 0.0, w); 4]);
        assert!(matches!(ok(0.0), Err(RationalPatchError::Weight { index: 0, .. })));
        assert!(matches!(ok(f64::NAN), Err(RationalPatchError::Weight { .. })));
        assert!(matches!(ok(-1.0), Err(RationalPatchError::Weight { .. })));
        assert!(ok(2.0).is_ok());
        assert!(matches!(RationalPatch::new([26, 1], vec![]), Err(RationalPatchError::Degree(26, 1))));
        assert!(matches!(RationalPatch::new([1, 1], vec![DVec4::ONE; 3]), Err(RationalPatchError::Count { .. })));
    }
}
