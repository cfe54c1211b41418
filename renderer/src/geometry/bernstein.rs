//! The Bernstein basis and de Casteljau's algorithm on control nets of any degree, for every
//! kind of patch and for the coefficients of their normals.

use crate::geometry::bezier_patch::Lerp;

/// Binomial coefficients `C(n, i)` for `n` up to 50 (twice the highest patch degree: products
/// of two polynomials), exact in f64.
pub(crate) static BINOMIAL: [[f64; 51]; 51] = {
    let mut c = [[0.0; 51]; 51];
    let mut n = 0;
    while n < 51 {
        c[n][0] = 1.0;
        let mut i = 1;
        while i <= n {
            c[n][i] = c[n - 1][i - 1] + if i < n { c[n - 1][i] } else { 0.0 };
            i += 1;
        }
        n += 1;
    }
    c
};

/// The Bernstein basis of degree `n <= 25` at `t`, `C(n, i) t^i (1 - t)^(n - i)`: 3n
/// multiplications where de Casteljau's triangle takes n^2 (a degree-14 fillet's basis was 15 %
/// of its Newton step), with the same relative error, O(n) ulps, each term a product of
/// factors of one sign on `[0, 1]`.
#[inline]
pub fn bernstein<const K: usize>(n: usize, t: f64, b: &mut [f64; K]) {
    let s = 1.0 - t;
    let c = &BINOMIAL[n];
    let mut p = 1.0;
    for x in b.iter_mut().take(n + 1) {
        *x = p;
        p *= t;
    }
    let mut q = 1.0;
    for i in (0..=n).rev() {
        b[i] *= q * c[i];
        q *= s;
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

/// The row restricted to `[t0, t1]`, which may reach beyond `[0, 1]`.
#[inline]
fn restrict_row<P: Lerp>(p: &mut [P], stride: usize, n: usize, t0: f64, t1: f64) {
    if t0 != 0.0 {
        split_row(p, stride, n, t0, false);
    }
    if t1 != 1.0 {
        let s = (t1 - t0) / (1.0 - t0);
        split_row(p, stride, n, s, true);
    }
}

/// The tensor-product Bézier grid of degree `deg` (`grid[i + (deg[0] + 1) j]`) restricted to
/// `[u0, u1] x [v0, v1]` (which may reach beyond `[0, 1]^2`), in place.
#[inline]
pub fn restrict_grid<P: Lerp>(grid: &mut [P], deg: [usize; 2], u0: f64, u1: f64, v0: f64, v1: f64) {
    let [m, n] = deg;
    if u0 != 0.0 || u1 != 1.0 {
        for j in 0..=n {
            restrict_row(&mut grid[(m + 1) * j..], 1, m, u0, u1);
        }
    }
    if v0 != 0.0 || v1 != 1.0 {
        for i in 0..=m {
            restrict_row(&mut grid[i..], m + 1, n, v0, v1);
        }
    }
}

/// Both halves at `t` of the tensor-product Bézier grid of degree `deg` (as in
/// [`restrict_grid`]), along `u` if `along_u` else along `v`: one de Casteljau pass per line
/// gives both (a restriction to each half would take two).
pub fn split_grid<P: Lerp>(grid: &[P], deg: [usize; 2], t: f64, along_u: bool) -> (Vec<P>, Vec<P>) {
    let [m, n] = deg;
    let (mut left, mut right) = (grid.to_vec(), grid.to_vec());
    let (lines, len, stride, step) = if along_u { (n + 1, m, 1, m + 1) } else { (m + 1, n, m + 1, 1) };
    for l in 0..lines {
        split_line(&mut left, &mut right, l * step, stride, len, t);
    }
    (left, right)
}

/// Both halves at `t` of the `len + 1` points at `stride` from `from` of `right`, which keeps
/// the right half while `left` gets the left: level k of de Casteljau's triangle overwrites
/// the first `len + 1 - k` points; its first point is the left half's k-th, its last the
/// right half's.
#[inline]
pub(crate) fn split_line<P: Lerp>(left: &mut [P], right: &mut [P], from: usize, stride: usize, len: usize, t: f64) {
    let at = |i: usize| from + i * stride;
    left[at(0)] = right[at(0)];
    for k in 1..=len {
        for i in 0..=len - k {
            right[at(i)] = right[at(i)].lerp_to(right[at(i + 1)], t);
        }
        left[at(k)] = right[at(0)];
    }
}

/// Whether the coefficients of a Bézier polynomial have one sign, not all zero: then the
/// polynomial has that sign wherever it is nonzero.
pub fn one_sign(coefficients: impl IntoIterator<Item = f64>) -> bool {
    let (lo, hi) =
        coefficients.into_iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| (lo.min(c), hi.max(c)));
    (lo >= 0.0 && hi > 0.0) || (hi <= 0.0 && lo < 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// De Casteljau's triangle, the reference.
    fn triangle(n: usize, t: f64) -> Vec<f64> {
        let mut b = vec![0.0; n + 1];
        b[0] = 1.0;
        for j in 1..=n {
            let mut saved = 0.0;
            for x in b.iter_mut().take(j) {
                let tmp = *x;
                *x = saved + (1.0 - t) * tmp;
                saved = t * tmp;
            }
            b[j] = saved;
        }
        b
    }

    #[test]
    fn the_product_form_is_the_triangle_to_a_few_ulps_for_every_degree() {
        for n in 0..=25 {
            for k in 0..=40 {
                // Inside [0, 1] and a little outside, where Newton's iterates may step.
                let t = -0.2 + 1.4 * k as f64 / 40.0;
                let mut b = [0.0; 26];
                bernstein(n, t, &mut b);
                let r = triangle(n, t);
                let scale: f64 = r.iter().map(|x| x.abs()).sum();
                for i in 0..=n {
                    assert!(
                        (b[i] - r[i]).abs() <= 64.0 * f64::EPSILON * scale,
                        "n {n} t {t} i {i}: {} vs {}",
                        b[i],
                        r[i]
                    );
                }
                if (0.0..=1.0).contains(&t) {
                    assert!((b[..=n].iter().sum::<f64>() - 1.0).abs() < 1e-14, "partition of unity, n {n} t {t}");
                }
            }
        }
    }

    #[test]
    fn derivatives_match_a_central_difference() {
        for n in 1..=25 {
            for t in [0.0, 0.13, 0.5, 0.91, 1.0] {
                let (mut b, mut d) = ([0.0; 26], [0.0; 26]);
                bernstein_derivs(n, t, &mut b, &mut d);
                let h = 1e-6;
                let (mut lo, mut hi) = ([0.0; 26], [0.0; 26]);
                bernstein(n, t - h, &mut lo);
                bernstein(n, t + h, &mut hi);
                let mut direct = [0.0; 26];
                bernstein(n, t, &mut direct);
                for i in 0..=n {
                    assert!((b[i] - direct[i]).abs() < 1e-15, "degree raise, n {n} t {t} i {i}");
                    let fd = (hi[i] - lo[i]) / (2.0 * h);
                    assert!((d[i] - fd).abs() < 1e-6 * (n * n) as f64, "n {n} t {t} i {i}: {} vs {fd}", d[i]);
                }
            }
        }
    }
}
