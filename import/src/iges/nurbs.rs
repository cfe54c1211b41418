//! Rational B-spline surfaces (entity 128) and curves (entity 126): parsing, evaluation
//! (de Boor basis functions, for measuring conversion error) and exact decomposition into
//! rational Bézier pieces by Boehm knot insertion.

use glam::{DVec2, DVec3};

use renderer::geometry::rational_patch::MAX_DEGREE;

use super::params::{EntityError, Params, R};

/// Homogeneous point `(x w, y w, z w, w)`.
pub type H = [f64; 4];

fn lerp4(a: H, b: H, t: f64) -> H {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t, a[3] + (b[3] - a[3]) * t]
}

pub fn project(h: H) -> DVec3 {
    DVec3::new(h[0], h[1], h[2]) / h[3]
}

#[derive(Clone, Debug)]
pub struct NurbsSurface {
    /// Degrees along s and t.
    pub deg: [usize; 2],
    /// Control point counts along s and t.
    pub n: [usize; 2],
    pub knots: [Vec<f64>; 2],
    /// Homogeneous control points, `i + n[0] j` with `i` along s.
    pub pts: Vec<H>,
    pub rational: bool,
}

#[derive(Clone, Debug)]
pub struct NurbsCurve {
    pub deg: usize,
    pub knots: Vec<f64>,
    pub pts: Vec<H>,
    pub rational: bool,
}

/// A rational Bézier piece of a surface over `[s0, s1] x [t0, t1]`.
#[derive(Clone, Debug)]
pub struct SurfacePiece {
    pub deg: [usize; 2],
    /// `(deg[0] + 1) (deg[1] + 1)` homogeneous points, `i + (deg[0] + 1) j`.
    pub pts: Vec<H>,
    pub s: [f64; 2],
    pub t: [f64; 2],
}

/// A rational Bézier piece of a curve over `[a, b]`.
#[derive(Clone, Debug)]
pub struct CurvePiece {
    pub pts: Vec<H>,
    /// The knot span `[a, b]` it covers.
    pub span: [f64; 2],
}

fn read_knots(p: &Params, at: usize, count: usize) -> R<Vec<f64>> {
    let mut k = Vec::with_capacity(count);
    for i in 0..count {
        let v = p.real(at + i)?;
        if !v.is_finite() {
            let msg = format!("entity {} (D {}): knot {i} is {v}", p.etype, p.de);
            return Err(EntityError::new(p.line(at + i), msg));
        }
        if let Some(&last) = k.last()
            && v < last
        {
            let msg = format!("entity {} (D {}): knots decrease ({last} then {v})", p.etype, p.de);
            return Err(EntityError::new(p.line(at + i), msg));
        }
        k.push(v);
    }
    let (first, last) = (k[0], k[count - 1]);
    let eps = 1e-12 * (last - first).abs().max(1e-300);
    for i in 1..count {
        if k[i] - k[i - 1] < eps {
            k[i] = k[i - 1]; // near-duplicate knots become exact multiplicities
        }
    }
    Ok(k)
}

/// Reads `count` weights and points; all-equal weights make the result polynomial.
fn read_points(p: &Params, wat: usize, pat: usize, count: usize, polynomial: bool) -> R<(Vec<H>, bool)> {
    let mut w = Vec::with_capacity(count);
    for i in 0..count {
        let v = if polynomial { 1.0 } else { p.real(wat + i)? };
        if !(v > 0.0 && v.is_finite()) {
            let msg = format!("entity {} (D {}): weight {i} is {v}, weights must be positive", p.etype, p.de);
            return Err(EntityError::new(p.line(wat + i), msg));
        }
        w.push(v);
    }
    let rational = w.iter().any(|x| (x - w[0]).abs() > 1e-12 * w[0]);
    let mut pts = Vec::with_capacity(count);
    for (i, &wi) in w.iter().enumerate() {
        let wi = if rational { wi } else { 1.0 };
        let q = pat + 3 * i;
        let c = [p.real(q)?, p.real(q + 1)?, p.real(q + 2)?];
        if !c.iter().all(|x| x.abs() <= super::model::MAX_COORDINATE) {
            let msg = format!(
                "entity {} (D {}): control point {i} at ({}, {}, {}): coordinates beyond {:e} are refused",
                p.etype,
                p.de,
                c[0],
                c[1],
                c[2],
                super::model::MAX_COORDINATE
            );
            return Err(EntityError::new(p.line(q), msg));
        }
        pts.push([c[0] * wi, c[1] * wi, c[2] * wi, wi]);
    }
    Ok((pts, rational))
}

/// Fails early (before allocating) when the record is shorter than its counts say.
pub fn need(p: &Params, count: usize) -> R<()> {
    if p.len() < count {
        let msg = format!(
            "entity {} (D {}): the counts need {} parameters, the record has {}",
            p.etype,
            p.de,
            count - 1,
            p.len() - 1
        );
        return Err(EntityError::new(p.last_line, msg));
    }
    Ok(())
}

fn check_degree(p: &Params, at: usize, deg: usize, n: usize) -> R<()> {
    if deg == 0 || deg > MAX_DEGREE || n < deg + 1 {
        let msg = format!(
            "entity {} (D {}): degree {deg} with {n} control points is not supported (degrees 1 to {MAX_DEGREE}, at least degree + 1 points)",
            p.etype, p.de
        );
        return Err(EntityError::new(p.line(at), msg));
    }
    Ok(())
}

fn check_domain(p: &Params, knots: &[f64], deg: usize, n: usize) -> R<()> {
    if knots[deg] >= knots[n] {
        let msg = format!("entity {} (D {}): empty parameter domain (degenerate knot vector)", p.etype, p.de);
        return Err(EntityError::new(p.line(1), msg));
    }
    Ok(())
}

impl NurbsSurface {
    /// Entity 128: K1, K2, M1, M2, PROP1-5, knots S, knots T, weights, points, U0 U1 V0 V1.
    pub fn from_params(p: &Params) -> R<Self> {
        let (k1, k2) = (p.count(1, 1 << 20)?, p.count(2, 1 << 20)?);
        let (m1, m2) = (p.count(3, 1 << 10)?, p.count(4, 1 << 10)?);
        let polynomial = p.int(7)? == 1;
        let (n1, n2) = (k1 + 1, k2 + 1);
        check_degree(p, 3, m1, n1)?;
        check_degree(p, 4, m2, n2)?;
        if n1 * n2 > 1 << 24 {
            return Err(EntityError::new(p.line(1), format!("{n1} x {n2} control points is too many")));
        }
        let (a, b) = (n1 + m1 + 1, n2 + m2 + 1);
        need(p, 10 + a + b + 4 * n1 * n2 - if polynomial { n1 * n2 } else { 0 })?;
        let ks = read_knots(p, 10, a)?;
        let kt = read_knots(p, 10 + a, b)?;
        let count = n1 * n2;
        let (pts, rational) = read_points(p, 10 + a + b, 10 + a + b + count, count, polynomial)?;
        check_domain(p, &ks, m1, n1)?;
        check_domain(p, &kt, m2, n2)?;
        Ok(Self { deg: [m1, m2], n: [n1, n2], knots: [ks, kt], pts, rational })
    }

    /// The parameter domain `[[s0, s1], [t0, t1]]` of the knot vectors.
    pub fn domain(&self) -> [[f64; 2]; 2] {
        let d = |k: usize| [self.knots[k][self.deg[k]], self.knots[k][self.n[k]]];
        [d(0), d(1)]
    }

    pub fn eval(&self, s: f64, t: f64) -> DVec3 {
        let (i0, bs) = basis(&self.knots[0], self.deg[0], self.n[0], s);
        let (j0, bt) = basis(&self.knots[1], self.deg[1], self.n[1], t);
        let mut h = [0.0; 4];
        for (b, &wt) in bt.iter().enumerate() {
            for (a, &ws) in bs.iter().enumerate() {
                let q = self.pts[(i0 + a) + self.n[0] * (j0 + b)];
                for (hc, qc) in h.iter_mut().zip(q) {
                    *hc += qc * ws * wt;
                }
            }
        }
        project(h)
    }

    /// The exact rational Bézier pieces, row by row (t outer, s inner).
    pub fn bezier_pieces(&self) -> Vec<SurfacePiece> {
        let [p, q] = self.deg;
        let [nu, nv] = self.n;
        let mut rows = Vec::with_capacity(nv);
        let mut ks = Vec::new();
        for j in 0..nv {
            let (k, r) = refine(&self.knots[0], p, &self.pts[nu * j..nu * (j + 1)]);
            ks = k;
            rows.push(r);
        }
        let nu2 = rows[0].len();
        let mut cols = Vec::with_capacity(nu2);
        let mut kt = Vec::new();
        for i in 0..nu2 {
            let col: Vec<H> = rows.iter().map(|r| r[i]).collect();
            let (k, c) = refine(&self.knots[1], q, &col);
            kt = k;
            cols.push(c);
        }
        let mut out = Vec::new();
        for (kv, t0, t1) in spans(&kt, q) {
            for &(ku, s0, s1) in &spans(&ks, p) {
                let mut pts = Vec::with_capacity((p + 1) * (q + 1));
                for b in 0..=q {
                    for a in 0..=p {
                        pts.push(cols[ku - p + a][kv - q + b]);
                    }
                }
                out.push(SurfacePiece { deg: [p, q], pts, s: [s0, s1], t: [t0, t1] });
            }
        }
        out
    }
}

impl NurbsCurve {
    /// Entity 126: K, M, PROP1-4, knots, weights, points, V0, V1, normal.
    pub fn from_params(p: &Params) -> R<Self> {
        let k = p.count(1, 1 << 22)?;
        let m = p.count(2, 1 << 10)?;
        let polynomial = p.int(5)? == 1;
        let n = k + 1;
        check_degree(p, 2, m, n)?;
        let a = n + m + 1;
        need(p, 7 + a + 3 * n + if polynomial { 0 } else { n })?;
        let knots = read_knots(p, 7, a)?;
        let (pts, rational) = read_points(p, 7 + a, 7 + a + n, n, polynomial)?;
        check_domain(p, &knots, m, n)?;
        Ok(Self { deg: m, knots, pts, rational })
    }

    pub fn eval(&self, u: f64) -> DVec2 {
        let n = self.pts.len();
        let (i0, b) = basis(&self.knots, self.deg, n, u);
        let mut h = [0.0; 4];
        for (a, &w) in b.iter().enumerate() {
            for (hc, qc) in h.iter_mut().zip(self.pts[i0 + a]) {
                *hc += qc * w;
            }
        }
        DVec2::new(h[0], h[1]) / h[3]
    }

    /// The curve's model-space point (the parameter-space curves use only x and y).
    pub fn eval3(&self, u: f64) -> DVec3 {
        let n = self.pts.len();
        let (i0, b) = basis(&self.knots, self.deg, n, u);
        let mut h = [0.0; 4];
        for (a, &w) in b.iter().enumerate() {
            for (hc, qc) in h.iter_mut().zip(self.pts[i0 + a]) {
                *hc += qc * w;
            }
        }
        project(h)
    }

    pub fn domain(&self) -> [f64; 2] {
        [self.knots[self.deg], self.knots[self.pts.len()]]
    }

    pub fn bezier_pieces(&self) -> Vec<CurvePiece> {
        let (k, pts) = refine(&self.knots, self.deg, &self.pts);
        spans(&k, self.deg)
            .into_iter()
            .map(|(s, a, b)| CurvePiece { pts: pts[s - self.deg..=s].to_vec(), span: [a, b] })
            .collect()
    }
}

/// The first index of the `deg + 1` nonzero basis functions at `u` and their values.
pub fn basis(knots: &[f64], deg: usize, n: usize, u: f64) -> (usize, Vec<f64>) {
    let u = u.clamp(knots[deg], knots[n]);
    let mut k = knots.partition_point(|&x| x <= u).saturating_sub(1).clamp(deg, n - 1);
    while k > deg && knots[k] == knots[k + 1] {
        k -= 1;
    }
    let mut nb = vec![0.0; deg + 1];
    let (mut left, mut right) = (vec![0.0; deg + 1], vec![0.0; deg + 1]);
    nb[0] = 1.0;
    for j in 1..=deg {
        left[j] = u - knots[k + 1 - j];
        right[j] = knots[k + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            let den = right[r + 1] + left[j - r];
            let temp = if den != 0.0 { nb[r] / den } else { 0.0 };
            nb[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        nb[j] = saved;
    }
    (k - deg, nb)
}

/// Boehm's algorithm: inserts `u` once.
fn insert(knots: &mut Vec<f64>, deg: usize, pts: &mut Vec<H>, u: f64) {
    let n = pts.len();
    let k = knots.partition_point(|&x| x <= u) - 1;
    let mut q = Vec::with_capacity(n + 1);
    for i in 0..=n {
        if i + deg <= k {
            q.push(pts[i]);
        } else if i > k || i >= n {
            q.push(pts[i - 1]);
        } else {
            let a = (u - knots[i]) / (knots[i + deg] - knots[i]);
            q.push(lerp4(pts[i - 1], pts[i], a));
        }
    }
    knots.insert(k + 1, u);
    *pts = q;
}

/// Raises every breakpoint of the domain `[knots[deg], knots[n]]` to multiplicity `deg`.
pub fn refine(knots: &[f64], deg: usize, pts: &[H]) -> (Vec<f64>, Vec<H>) {
    let n = pts.len();
    let (mut k, mut p) = (knots.to_vec(), pts.to_vec());
    let mut values: Vec<f64> = knots[deg..=n].to_vec();
    values.dedup();
    for u in values {
        let mult = knots.iter().filter(|&&x| x == u).count();
        for _ in mult..deg {
            insert(&mut k, deg, &mut p, u);
        }
    }
    (k, p)
}

/// The nonempty spans `(k, a, b)` of a refined knot vector: the Bézier piece over `[a, b]` has
/// the control points `k - deg ..= k`.
pub fn spans(knots: &[f64], deg: usize) -> Vec<(usize, f64, f64)> {
    let n = knots.len() - deg - 1;
    (deg..n).filter(|&k| knots[k] < knots[k + 1]).map(|k| (k, knots[k], knots[k + 1])).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_match_the_curve() {
        // A rational quadratic with interior knots of multiplicity 1, unclamped at the end.
        let knots = vec![0.0, 0.0, 0.0, 0.3, 0.5, 0.9, 1.2, 1.4];
        let pts: Vec<H> = (0..5)
            .map(|i| {
                let w = 1.0 + 0.3 * i as f64;
                [i as f64 * w, ((i * i) % 3) as f64 * w, 0.0, w]
            })
            .collect();
        let c = NurbsCurve { deg: 2, knots, pts, rational: true };
        let (k, _) = refine(&c.knots, 2, &c.pts);
        let pieces = c.bezier_pieces();
        let sp = spans(&k, 2);
        assert_eq!(pieces.len(), 3);
        for (piece, (_, a, b)) in pieces.iter().zip(sp) {
            for s in 0..=10 {
                let x = s as f64 / 10.0;
                let (y, m) = (1.0 - x, [(1.0 - x) * (1.0 - x), 2.0 * x * (1.0 - x), x * x]);
                let _ = y;
                let mut h = [0.0; 4];
                for (i, w) in m.iter().enumerate() {
                    for (hc, qc) in h.iter_mut().zip(piece.pts[i]) {
                        *hc += qc * w;
                    }
                }
                let got = DVec2::new(h[0], h[1]) / h[3];
                let want = c.eval(a + (b - a) * x);
                assert!((got - want).length() < 1e-12, "{got} {want}");
            }
        }
    }
}
