//! Entities 112 (parametric spline curve) and 114 (parametric spline surface): piecewise
//! cubic polynomials in power form over break points, as older CAD systems (and IGES 1.0
//! writers) emit them. Each segment or patch converts exactly to a cubic Bézier by rescaling
//! its local parameter to `[0, 1]` and changing from the power to the Bernstein basis.

use glam::{DVec2, DVec3};

use super::nurbs::{CurvePiece, H, SurfacePiece, need};
use super::params::{EntityError, Params, R};

/// Power-basis coefficients `c[a]` of `sum c[a] s^a` over `s in [0, h]` to the Bernstein
/// coefficients over `u = s / h in [0, 1]`: `b[k] = sum_{a <= k} C(k, a) / C(3, a) c[a] h^a`.
fn power_to_bernstein<T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>>(
    c: [T; 4],
    h: f64,
) -> [T; 4] {
    const BINOM: [[f64; 4]; 4] =
        [[1.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0], [1.0, 2.0, 1.0, 0.0], [1.0, 3.0, 3.0, 1.0]];
    let scaled = [c[0], c[1] * h, c[2] * (h * h), c[3] * (h * h * h)];
    std::array::from_fn(|k| {
        let mut b = scaled[0];
        for a in 1..=k {
            b = b + scaled[a] * (BINOM[k][a] / BINOM[3][a]);
        }
        b
    })
}

fn breaks(p: &Params, at: usize, count: usize) -> R<Vec<f64>> {
    let mut t = Vec::with_capacity(count);
    for i in 0..count {
        let v = p.real(at + i)?;
        if t.last().is_some_and(|&last| v <= last) {
            let msg = format!("entity {} (D {}): break points must increase ({v} after {:?})", p.etype, p.de, t.last());
            return Err(EntityError::new(p.line(at + i), msg));
        }
        t.push(v);
    }
    Ok(t)
}

/// An entity 114: `M x N` bicubic patches in power form, `X(s, t) = sum c[a + 4 b] s^a t^b`
/// with `s = u - TU(i)`, `t = v - TV(j)` (IGES 5.3, section 4.5).
#[derive(Clone, Debug)]
pub struct SplineSurface {
    pub tu: Vec<f64>,
    pub tv: Vec<f64>,
    /// Per patch (`j + N i`, u segment outer as the file orders them), 16 coefficients.
    pub coeffs: Vec<[DVec3; 16]>,
}

impl SplineSurface {
    /// CTYPE, PTYPE, M, N, TU(1..M+1), TV(1..N+1), then 48 coefficients per patch; the
    /// arbitrary values the file adds after each column and at the end are not needed.
    pub fn from_params(p: &Params) -> R<Self> {
        let (m, n) = (p.count(3, 1 << 16)?, p.count(4, 1 << 16)?);
        if m == 0 || n == 0 || m * n > 1 << 22 {
            return Err(EntityError::about(114, p.de, p.line(3), format!("{m} x {n} patches")));
        }
        let at = 5 + m + 1 + n + 1;
        // Patch (i, j) starts after i full columns of N + 1 (the extra one arbitrary).
        let start = |i: usize, j: usize| at + 48 * (i * (n + 1) + j);
        need(p, start(m - 1, n - 1) + 48)?;
        let tu = breaks(p, 5, m + 1)?;
        let tv = breaks(p, 6 + m, n + 1)?;
        let mut coeffs = Vec::with_capacity(m * n);
        for i in 0..m {
            for j in 0..n {
                let s = start(i, j);
                let mut c = [DVec3::ZERO; 16];
                for (k, ck) in c.iter_mut().enumerate() {
                    *ck = DVec3::new(p.real(s + k)?, p.real(s + 16 + k)?, p.real(s + 32 + k)?);
                }
                coeffs.push(c);
            }
        }
        Ok(Self { tu, tv, coeffs })
    }

    pub fn domain(&self) -> [[f64; 2]; 2] {
        [[self.tu[0], self.tu[self.tu.len() - 1]], [self.tv[0], self.tv[self.tv.len() - 1]]]
    }

    fn segment(t: &[f64], x: f64) -> usize {
        t.partition_point(|&b| b <= x).saturating_sub(1).min(t.len() - 2)
    }

    /// The surface at `(u, v)`, evaluated in power form (independently of the conversion).
    pub fn eval(&self, u: f64, v: f64) -> DVec3 {
        let (i, j) = (Self::segment(&self.tu, u), Self::segment(&self.tv, v));
        let c = &self.coeffs[j + (self.tv.len() - 1) * i];
        let (s, t) = (u - self.tu[i], v - self.tv[j]);
        let mut out = DVec3::ZERO;
        for b in (0..4).rev() {
            let row = ((c[3 + 4 * b] * s + c[2 + 4 * b]) * s + c[1 + 4 * b]) * s + c[4 * b];
            out = out * t + row;
        }
        out
    }

    /// The exact bicubic Bézier pieces (polynomial, weight 1), as [`SurfacePiece`]s.
    pub fn pieces(&self) -> Vec<SurfacePiece> {
        let n = self.tv.len() - 1;
        let mut out = Vec::with_capacity(self.coeffs.len());
        for (k, c) in self.coeffs.iter().enumerate() {
            let (i, j) = (k / n, k % n);
            let (hu, hv) = (self.tu[i + 1] - self.tu[i], self.tv[j + 1] - self.tv[j]);
            // Along s for each power of t, then along t for each Bernstein index in s.
            let rows: [[DVec3; 4]; 4] =
                std::array::from_fn(|b| power_to_bernstein(std::array::from_fn(|a| c[a + 4 * b]), hu));
            let mut pts = vec![[0.0; 4]; 16];
            for a in 0..4 {
                let col = power_to_bernstein([rows[0][a], rows[1][a], rows[2][a], rows[3][a]], hv);
                for (b, q) in col.iter().enumerate() {
                    pts[a + 4 * b] = [q.x, q.y, q.z, 1.0];
                }
            }
            out.push(SurfacePiece {
                deg: [3, 3],
                pts,
                s: [self.tu[i], self.tu[i + 1]],
                t: [self.tv[j], self.tv[j + 1]],
            });
        }
        out
    }
}

/// An entity 112 read in two dimensions (a parameter-space trim curve): cubic segments
/// `sum c[a] s^a`, `s = x - T(i)`, over increasing break points.
#[derive(Clone, Debug)]
pub struct SplineCurve {
    pub t: Vec<f64>,
    pub coeffs: Vec<[DVec2; 4]>,
}

impl SplineCurve {
    /// CTYPE, H, NDIM, N, T(1..N+1), then 12 coefficients a segment (x, y, z; z unused).
    pub fn from_params(p: &Params) -> R<Self> {
        let n = p.count(4, 1 << 20)?;
        let ndim = p.int(3)?;
        if n == 0 || !(2..=3).contains(&ndim) {
            return Err(EntityError::about(112, p.de, p.line(3), format!("{n} segments of dimension {ndim}")));
        }
        let at = 5 + n + 1;
        need(p, at + 12 * n)?;
        let t = breaks(p, 5, n + 1)?;
        let mut coeffs = Vec::with_capacity(n);
        for i in 0..n {
            let s = at + 12 * i;
            let mut c = [DVec2::ZERO; 4];
            for (a, ca) in c.iter_mut().enumerate() {
                *ca = DVec2::new(p.real(s + a)?, p.real(s + 4 + a)?);
            }
            coeffs.push(c);
        }
        Ok(Self { t, coeffs })
    }

    /// The curve at `x`, in power form.
    pub fn eval(&self, x: f64) -> DVec2 {
        let i = SplineSurface::segment(&self.t, x);
        let (c, s) = (&self.coeffs[i], x - self.t[i]);
        ((c[3] * s + c[2]) * s + c[1]) * s + c[0]
    }

    /// The exact cubic Bézier pieces over the break-point spans.
    pub fn pieces(&self) -> Vec<CurvePiece> {
        (self.coeffs.iter().enumerate())
            .map(|(i, c)| {
                let b = power_to_bernstein(*c, self.t[i + 1] - self.t[i]);
                CurvePiece {
                    pts: b.iter().map(|q| [q.x, q.y, 0.0, 1.0] as H).collect(),
                    span: [self.t[i], self.t[i + 1]],
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_basis_converts_exactly() {
        // x(s) = 1 - 2 s + 0.5 s^2 + 3 s^3 over [0, 0.7].
        let c = [1.0, -2.0, 0.5, 3.0];
        let h = 0.7;
        let b = power_to_bernstein(c, h);
        for k in 0..=10 {
            let u = k as f64 / 10.0;
            let s = u * h;
            let want = c[0] + c[1] * s + c[2] * s * s + c[3] * s * s * s;
            let w = 1.0 - u;
            let got = b[0] * w * w * w + 3.0 * b[1] * u * w * w + 3.0 * b[2] * u * u * w + b[3] * u * u * u;
            assert!((got - want).abs() < 1e-14, "{u}: {got} vs {want}");
        }
    }
}
