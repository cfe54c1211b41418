//! Second derivatives of a patch, for surface analysis (curvature, continuity): the point
//! with its first and second partial derivatives, exactly from the control net (Bernstein
//! derivatives, Farin, "Curves and Surfaces for CAGD", 5.3; the quotient rule for the
//! rational ones, Piegl & Tiller, "The NURBS Book", 4.5). New functions beside
//! [`Patch::eval_derivs`], which the intersector keeps using.

use glam::{DVec3, DVec4};

use crate::geometry::bernstein::bernstein;
use crate::geometry::patch::Patch;
use crate::geometry::rational_patch::MAX_DEGREE;

const K: usize = MAX_DEGREE + 1;

/// `S`, `S_u`, `S_v`, `S_uu`, `S_uv`, `S_vv` at a parameter point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceJet {
    pub p: DVec3,
    pub du: DVec3,
    pub dv: DVec3,
    pub duu: DVec3,
    pub duv: DVec3,
    pub dvv: DVec3,
}

/// The degree-`n` Bernstein basis at `t` with its first and second derivatives:
/// `B'_i = n (B^{n-1}_{i-1} - B^{n-1}_i)`,
/// `B''_i = n (n - 1) (B^{n-2}_{i-2} - 2 B^{n-2}_{i-1} + B^{n-2}_i)`.
fn basis2(n: usize, t: f64) -> ([f64; K], [f64; K], [f64; K]) {
    let (mut b, mut d1, mut d2) = ([0.0; K], [0.0; K], [0.0; K]);
    bernstein(n, t, &mut b);
    if n >= 1 {
        let mut l = [0.0; K];
        bernstein(n - 1, t, &mut l);
        let nf = n as f64;
        for i in 0..=n {
            let a = if i >= 1 { l[i - 1] } else { 0.0 };
            let c = if i < n { l[i] } else { 0.0 };
            d1[i] = nf * (a - c);
        }
    }
    if n >= 2 {
        let mut l = [0.0; K];
        bernstein(n - 2, t, &mut l);
        let f = (n * (n - 1)) as f64;
        let at = |i: isize| if (0..=(n as isize - 2)).contains(&i) { l[i as usize] } else { 0.0 };
        for i in 0..=n {
            let i = i as isize;
            d2[i as usize] = f * (at(i - 2) - 2.0 * at(i - 1) + at(i));
        }
    }
    (b, d1, d2)
}

/// The jet of `H(u, v) = sum B_i(u) B_j(v) H_ij` over a homogeneous net `cp[i + (m + 1) j]`
/// of degree `[m, n]`, projected by the quotient rule.
fn jet_of(deg: [usize; 2], cp: impl Fn(usize, usize) -> DVec4, u: f64, v: f64) -> SurfaceJet {
    let [m, n] = deg;
    let (bu, du, duu) = basis2(m, u);
    let (bv, dv, dvv) = basis2(n, v);
    let mut h = [DVec4::ZERO; 6]; // H, H_u, H_v, H_uu, H_uv, H_vv
    for j in 0..=n {
        // The row's curve along u and its u-derivatives.
        let (mut c, mut cu, mut cuu) = (DVec4::ZERO, DVec4::ZERO, DVec4::ZERO);
        for i in 0..=m {
            let q = cp(i, j);
            c += q * bu[i];
            cu += q * du[i];
            cuu += q * duu[i];
        }
        h[0] += c * bv[j];
        h[1] += cu * bv[j];
        h[2] += c * dv[j];
        h[3] += cuu * bv[j];
        h[4] += cu * dv[j];
        h[5] += c * dvv[j];
    }
    let w = h[0].w;
    let xyz = |q: DVec4| q.truncate();
    let p = xyz(h[0]) / w;
    let su = (xyz(h[1]) - p * h[1].w) / w;
    let sv = (xyz(h[2]) - p * h[2].w) / w;
    // (w S)'' = H'': S_uu = (H_uu - 2 w_u S_u - w_uu S) / w, and so on.
    let suu = (xyz(h[3]) - su * (2.0 * h[1].w) - p * h[3].w) / w;
    let suv = (xyz(h[4]) - su * h[2].w - sv * h[1].w - p * h[4].w) / w;
    let svv = (xyz(h[5]) - sv * (2.0 * h[2].w) - p * h[5].w) / w;
    SurfaceJet { p, du: su, dv: sv, duu: suu, duv: suv, dvv: svv }
}

impl Patch {
    /// The point and its first and second partial derivatives at `(u, v)`, exact.
    pub fn eval_jet(&self, u: f64, v: f64) -> SurfaceJet {
        match self {
            Patch::Bicubic(b) => jet_of([3, 3], |i, j| b.cp[4 * j + i].extend(1.0), u, v),
            Patch::Rational(r) => {
                let m = r.deg[0] + 1;
                jet_of(r.deg, |i, j| r.cp[i + m * j], u, v)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bezier_patch::BezierPatch;
    use crate::geometry::rational_patch::RationalPatch;

    fn wavy_bicubic() -> BezierPatch {
        let mut cp = [DVec3::ZERO; 16];
        for j in 0..4 {
            for i in 0..4 {
                let (x, y) = (i as f64, j as f64);
                cp[4 * j + i] = DVec3::new(x + 0.2 * y * y, y, (x * 1.3).sin() + 0.4 * (y * x).cos());
            }
        }
        BezierPatch::new(cp)
    }

    /// Central differences of the first derivatives against the exact second ones.
    fn check(p: &Patch) {
        let h = 1e-5;
        for &(u, v) in &[(0.3, 0.6), (0.05, 0.9), (0.5, 0.5), (0.97, 0.12)] {
            let j = p.eval_jet(u, v);
            let d = p.eval_derivs(u, v);
            assert!((j.p - d.p).length() < 1e-12 && (j.du - d.du).length() < 1e-10 && (j.dv - d.dv).length() < 1e-10);
            let (a, b) = (p.eval_derivs(u + h, v), p.eval_derivs(u - h, v));
            let (c, e) = (p.eval_derivs(u, v + h), p.eval_derivs(u, v - h));
            let scale = j.duu.length().max(j.dvv.length()).max(j.duv.length()).max(1.0);
            assert!(((a.du - b.du) / (2.0 * h) - j.duu).length() < 1e-5 * scale, "S_uu at {u} {v}");
            assert!(((c.dv - e.dv) / (2.0 * h) - j.dvv).length() < 1e-5 * scale, "S_vv at {u} {v}");
            assert!(((c.du - e.du) / (2.0 * h) - j.duv).length() < 1e-5 * scale, "S_uv at {u} {v}");
            assert!(((a.dv - b.dv) / (2.0 * h) - j.duv).length() < 1e-5 * scale, "S_vu at {u} {v}");
        }
    }

    #[test]
    fn second_derivatives_match_differences_of_the_first() {
        let b = wavy_bicubic();
        check(&Patch::Bicubic(b));
        // The same bicubic as a rational patch with uneven weights, and a degree 5 x 2 one.
        let cp: Vec<DVec4> =
            b.cp.iter()
                .enumerate()
                .map(|(k, q)| (*q * (1.0 + 0.3 * (k as f64).sin().abs())).extend(1.0 + 0.3 * (k as f64).sin().abs()))
                .collect();
        check(&Patch::Rational(RationalPatch::new([3, 3], cp).expect("net")));
        let cp: Vec<DVec4> = (0..18)
            .map(|k| {
                let (i, j) = ((k % 6) as f64, (k / 6) as f64);
                let w = 0.7 + 0.1 * ((k * 7) % 5) as f64;
                DVec4::new(i * w, j * w, (i * 0.7 + j).cos() * w, w)
            })
            .collect();
        check(&Patch::Rational(RationalPatch::new([5, 2], cp).expect("net")));
    }
}
