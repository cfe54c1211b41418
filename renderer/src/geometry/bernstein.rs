//! The Bernstein basis and de Casteljau's algorithm on control nets of any degree, for every
//! kind of patch and for the coefficients of their normals.

use crate::geometry::bezier_patch::Lerp;

/// The Bernstein basis of degree `n` at `t` (de Casteljau's triangle: stable for any degree).
#[inline]
pub fn bernstein<const K: usize>(n: usize, t: f64, b: &mut [f64; K]) {
    let s = 1.0 - t;
    b[0] = 1.0;
    for j in 1..=n {
        let mut saved = 0.0;
        for x in b.iter_mut().take(j) {
            let tmp = *x;
            *x = saved + s * tmp;
            saved = t * tmp;
        }
        b[j] = saved;
    }
}

/// The Bernstein basis of degree `n` at `t` and its derivative,
/// `B'_i = n (B^{n-1}_{i-1} - B^{n-1}_i)`.
#[inline]
pub fn bernstein_derivs<const K: usize>(n: usize, t: f64, b: &mut [f64; K], d: &mut [f64; K]) {
    bernstein(n - 1, t, b);
    let nf = n as f64;
    d[0] = -nf * b[0];
    for i in 1..n {
        d[i] = nf * (b[i - 1] - b[i]);
    }
    d[n] = nf * b[n - 1];
    // Raise b to degree n.
    let s = 1.0 - t;
    let mut saved = 0.0;
    for x in b.iter_mut().take(n) {
        let tmp = *x;
        *x = saved + s * tmp;
        saved = t * tmp;
    }
    b[n] = saved;
}

/// De Casteljau on a strided row of `n + 1` points: the row restricted to `[0, t]` (`left`)
/// or `[t, 1]`, in place.
#[inline]
fn split_row<P: Lerp>(p: &mut [P], stride: usize, n: usize, t: f64, left: bool) {
    let at = |i: usize| i * stride;
    if left {
        // q_k = first point of level k.
        for k in 1..=n {
            for i in (k..=n).rev() {
                p[at(i)] = p[at(i - 1)].lerp_to(p[at(i)], t);
            }
        }
    } else {
        for k in 1..=n {
            for i in 0..=n - k {
                p[at(i)] = p[at(i)].lerp_to(p[at(i + 1)], t);
            }
        }
    }
}

#[inline]
fn restrict_row<P: Lerp>(p: &mut [P], stride: usize, n: usize, t0: f64, t1: f64) {
    if t0 > 0.0 {
        split_row(p, stride, n, t0, false);
    }
    if t1 < 1.0 {
        let s = (t1 - t0) / (1.0 - t0);
        split_row(p, stride, n, s, true);
    }
}

/// The tensor-product Bézier grid of degree `deg` (`grid[i + (deg[0] + 1) j]`) restricted to
/// `[u0, u1] x [v0, v1]`, in place.
#[inline]
pub fn restrict_grid<P: Lerp>(grid: &mut [P], deg: [usize; 2], u0: f64, u1: f64, v0: f64, v1: f64) {
    let [m, n] = deg;
    if u0 > 0.0 || u1 < 1.0 {
        for j in 0..=n {
            restrict_row(&mut grid[(m + 1) * j..], 1, m, u0, u1);
        }
    }
    if v0 > 0.0 || v1 < 1.0 {
        for i in 0..=m {
            restrict_row(&mut grid[i..], m + 1, n, v0, v1);
        }
    }
}

/// Whether the coefficients of a Bézier polynomial have one sign, not all zero: then the
/// polynomial has that sign wherever it is nonzero.
pub fn one_sign(coefficients: impl IntoIterator<Item = f64>) -> bool {
    let (lo, hi) =
        coefficients.into_iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| (lo.min(c), hi.max(c)));
    (lo >= 0.0 && hi > 0.0) || (hi <= 0.0 && lo < 0.0)
}
