//! Progressive directional light samples of an environment map (paper section 4.1): `N`
//! directions placed by importance (luminance times solid angle), in the order of a (0, 2)
//! sequence, so that any first `k` of them, with power scaled by `N / k`, is itself a
//! stratified, consistent coarser set, and the powers of all of them integrate the map.

use glam::DVec3;

use crate::environment::{EnvMap, luminance};

/// One directional light: the direction it comes from and the irradiance it carries onto a
/// surface facing it (`L / (N pdf)`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    pub dir: DVec3,
    pub power: DVec3,
}

/// The map's texel distribution, ready for sampling.
#[derive(Clone, Debug)]
pub struct LightDistribution {
    /// Cumulative row weights, `rows[h] = total`.
    rows: Vec<f64>,
    /// Cumulative texel weights per row, `width + 1` entries each.
    cols: Vec<f64>,
    width: usize,
    total: f64,
    /// Guide tables (Chen & Asau 1974, the cutpoint method): for bucket `k` of `rows` and
    /// of each row of `cols`, the bucket of the table that holds the value at the bucket's
    /// lower end, so that a look-up scans a step or two instead of a binary search (which
    /// took a third of an exterior frame). The result is the binary search's, exactly.
    row_guide: Guide,
    col_guides: Vec<u32>,
}

/// A guide over one cumulative table: `start[k]` is the table's bucket at `k * step`.
#[derive(Clone, Debug)]
struct Guide {
    start: Vec<u32>,
    step: f64,
}

impl Guide {
    fn new(cdf: &[f64], buckets: usize, out: &mut Vec<u32>) -> Self {
        let total = cdf[cdf.len() - 1];
        let step = total / buckets as f64;
        let mut i = 0;
        for k in 0..buckets {
            let x = k as f64 * step;
            // The first entry with cdf > x, as `upper_index` finds it.
            while i < cdf.len() && cdf[i] <= x {
                i += 1;
            }
            out.push(i.saturating_sub(1).min(cdf.len() - 2) as u32);
        }
        Self { start: Vec::new(), step }
    }

    /// [`upper_index`] of `x`, starting from the guide's bucket (`start` is this table's
    /// slice of starts).
    #[inline]
    fn find(cdf: &[f64], start: &[u32], step: f64, x: f64) -> usize {
        if !(step > 0.0) || !(x >= 0.0) {
            return upper_index(cdf, x);
        }
        let mut k = ((x / step) as usize).min(start.len() - 1);
        // Rounding may put x just below its bucket's lower end: step back.
        while k > 0 && k as f64 * step > x {
            k -= 1;
        }
        let mut i = start[k] as usize;
        let last = cdf.len() - 2;
        while i < last && cdf[i + 1] <= x {
            i += 1;
        }
        i
    }
}

/// The `i`-th point of the 2D Sobol (0, 2) sequence, XOR-scrambled by `scramble`
/// (a random digit scramble keeps the net property; Kollig & Keller 2002).
fn sobol_02(i: u32, scramble: (u32, u32)) -> (f64, f64) {
    let (a, b) = crate::sampling::sobol_02_bits(i);
    let f = |x: u32| x as f64 * (1.0 / 4_294_967_296.0);
    (f(a ^ scramble.0), f(b ^ scramble.1))
}

fn upper_index(cdf: &[f64], x: f64) -> usize {
    // The first entry with cdf > x, minus one: the bucket containing x.
    cdf.partition_point(|&c| c <= x).saturating_sub(1).min(cdf.len() - 2)
}

impl LightDistribution {
    pub fn new(map: &EnvMap) -> Self {
        let (w, h) = (map.width as usize, map.height as usize);
        let mut rows = Vec::with_capacity(h + 1);
        let mut cols = Vec::with_capacity(h * (w + 1));
        let mut total = 0.0;
        rows.push(0.0);
        for y in 0..h {
            let omega = map.texel_solid_angle(y as u32);
            let mut acc = 0.0;
            cols.push(0.0);
            for x in 0..w {
                acc += luminance(map.texels[y * w + x]).max(0.0) as f64 * omega;
                cols.push(acc);
            }
            total += acc;
            rows.push(total);
        }
        let mut row_start = Vec::with_capacity(h);
        let mut row_guide = Guide::new(&rows, h.max(1), &mut row_start);
        row_guide.start = row_start;
        let mut col_guides = Vec::with_capacity(h * w);
        for y in 0..h {
            Guide::new(&cols[y * (w + 1)..(y + 1) * (w + 1)], w.max(1), &mut col_guides);
        }
        Self { rows, cols, width: w, total, row_guide, col_guides }
    }

    /// Luminance-weighted integral of the map (before `intensity`).
    pub fn total(&self) -> f64 {
        self.total
    }

    /// The texel `(x, y)` that `(a, b)` in `[0, 1)^2` picks (row by `b`, texel within it by
    /// `a`, each with probability proportional to its weight) and where inside it: the leftover
    /// fractions `(fx, fy)` of both coordinates, uniform in the texel's `(s, t)` rectangle.
    #[inline]
    fn locate(&self, a: f64, b: f64) -> (usize, usize, f64, f64) {
        let y = Guide::find(&self.rows, &self.row_guide.start, self.row_guide.step, b * self.total);
        let row = &self.cols[y * (self.width + 1)..(y + 1) * (self.width + 1)];
        let row_total = row[self.width];
        let guide = &self.col_guides[y * self.width..(y + 1) * self.width];
        let x = Guide::find(row, guide, row_total / self.width as f64, a * row_total);
        let fy = ((b * self.total - self.rows[y]) / (self.rows[y + 1] - self.rows[y])).clamp(0.0, 1.0);
        let fx = ((a * row_total - row[x]) / (row[x + 1] - row[x]).max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
        (x, y, fx, fy)
    }

    /// One direction drawn from the map's distribution by `u` in `[0, 1)^2`, with its density
    /// per unit solid angle ([`LightDistribution::pdf`]): the light-sampling strategy of a
    /// path tracer's next-event estimation, whose density multiple importance sampling needs
    /// exactly (Veach 1997, ch. 9). `None` where the map is black or at a pole.
    pub fn sample_dir(&self, map: &EnvMap, u: (f64, f64)) -> Option<(DVec3, f64)> {
        if self.total <= 0.0 {
            return None;
        }
        let (x, y, fx, fy) = self.locate(u.0, u.1);
        let dir = map.direction((x as f64 + fx) / map.width as f64, (y as f64 + fy) / map.height as f64);
        let pdf = self.pdf(map, dir);
        (pdf > 0.0 && pdf.is_finite()).then_some((dir, pdf))
    }

    /// The density per unit solid angle with which [`LightDistribution::sample_dir`] draws
    /// `dir`: the texel's probability `lum omega / total`, spread uniformly over the texel's
    /// `(s, t)` rectangle (area `1 / (w h)`), and `d omega = 2 pi^2 sin(theta) ds dt`
    /// (pbrt-v4's image infinite light, with the exact Jacobian instead of the texel mean).
    pub fn pdf(&self, map: &EnvMap, dir: DVec3) -> f64 {
        if self.total <= 0.0 {
            return 0.0;
        }
        let (s, t) = map.position(dir);
        let x = ((s * map.width as f64) as usize).min(self.width - 1);
        let y = ((t * map.height as f64) as usize).min(map.height as usize - 1);
        let row = &self.cols[y * (self.width + 1)..(y + 1) * (self.width + 1)];
        let p = (row[x + 1] - row[x]) / self.total;
        let sin_theta = (t * std::f64::consts::PI).sin();
        if sin_theta <= 0.0 {
            return 0.0;
        }
        p * (map.width as f64 * map.height as f64) / (2.0 * std::f64::consts::PI * std::f64::consts::PI * sin_theta)
    }

    /// Samples `first..first + count` of an `n`-sample set; `seed` scrambles the sequence
    /// (a fresh set per frame for progressive refinement, the same set for the same seed).
    pub fn samples(&self, map: &EnvMap, n: usize, first: usize, count: usize, seed: u64) -> Vec<LightSample> {
        if self.total <= 0.0 || n == 0 {
            return Vec::new();
        }
        let scramble = if seed == 0 {
            (0, 0)
        } else {
            let h = crate::sampling::mix64(seed);
            (h as u32, (h >> 32) as u32)
        };
        let (w, h) = (map.width as f64, map.height as f64);
        (first..(first + count).min(n))
            .map(|i| {
                let (a, b) = sobol_02(i as u32, scramble);
                let (x, y, fx, fy) = self.locate(a, b);
                let dir = map.direction((x as f64 + fx) / w, (y as f64 + fy) / h);
                let l = map.texels[y * self.width + x].as_dvec3() * map.intensity as f64;
                let lum = luminance(map.texels[y * self.width + x]) as f64 * map.intensity as f64;
                // L / (N pdf) with pdf = lum * omega / total per unit solid angle of the texel:
                // every sample carries the same luminance, total / N.
                let power =
                    if lum > 0.0 { l * (self.total * map.intensity as f64 / (lum * n as f64)) } else { DVec3::ZERO };
                LightSample { dir, power }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A map with a bright warm disc on a dim blue sky and a dark ground.
    fn test_map() -> EnvMap {
        let (w, h) = (128u32, 64u32);
        let mut t = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let (dx, dy) = (x as f32 - 40.0, y as f32 - 20.0);
                let c = if dx * dx + dy * dy < 16.0 {
                    Vec3::new(50.0, 40.0, 20.0)
                } else if y < h / 2 {
                    Vec3::new(0.3, 0.4, 0.9)
                } else {
                    Vec3::splat(0.05)
                };
                t.push(c);
            }
        }
        EnvMap::new(w, h, t).expect("map")
    }

    #[test]
    fn powers_integrate_the_map() {
        let m = test_map();
        let d = LightDistribution::new(&m);
        let s = d.samples(&m, 4096, 0, 4096, 0);
        let sum: DVec3 = s.iter().map(|x| x.power).sum();
        let exact = m.integral();
        let lum = |v: DVec3| 0.2126 * v.x + 0.7152 * v.y + 0.0722 * v.z;
        assert!((lum(sum) - lum(exact)).abs() < 1e-6 * lum(exact), "luminance {} vs {}", lum(sum), lum(exact));
        assert!((sum - exact).length() < 0.02 * exact.length(), "rgb {sum} vs {exact}");
    }

    #[test]
    fn the_guide_tables_find_what_the_binary_search_finds() {
        // Zero-weight runs (a black band) make equal entries; every x lands where the search says.
        let mut m = test_map();
        for t in &mut m.texels[128 * 30..128 * 34] {
            *t = Vec3::ZERO;
        }
        let d = LightDistribution::new(&m);
        let mut r = 0x2545_f491_4f6c_dd1du64;
        for k in 0..200_000u32 {
            r = crate::sampling::mix64(r ^ k as u64);
            let x = match k % 4 {
                0 => (r >> 11) as f64 / (1u64 << 53) as f64 * d.total,
                // Exactly on entries and just beside them.
                1 => d.rows[(r % d.rows.len() as u64) as usize],
                2 => d.rows[(r % d.rows.len() as u64) as usize].next_down(),
                _ => d.rows[(r % d.rows.len() as u64) as usize].next_up().min(d.total),
            };
            let got = Guide::find(&d.rows, &d.row_guide.start, d.row_guide.step, x);
            assert_eq!(got, upper_index(&d.rows, x), "row of {x}");
            let y = got;
            let row = &d.cols[y * (d.width + 1)..(y + 1) * (d.width + 1)];
            let xr = ((r >> 7) as f64 / (1u64 << 57) as f64) * row[d.width];
            let g = &d.col_guides[y * d.width..(y + 1) * d.width];
            assert_eq!(Guide::find(row, g, row[d.width] / d.width as f64, xr), upper_index(row, xr), "texel of {xr}");
        }
    }

    #[test]
    fn samples_follow_luminance_times_solid_angle() {
        // Chi-square over an 8 x 4 grid of map cells (pbrt's sampling tests).
        let m = test_map();
        let d = LightDistribution::new(&m);
        let n = 1 << 16;
        let mut counts = [0f64; 32];
        for s in d.samples(&m, n, 0, n, 7) {
            let (u, v) = m.position(s.dir);
            counts[((v * 4.0) as usize).min(3) * 8 + ((u * 8.0) as usize).min(7)] += 1.0;
        }
        let mut expected = [0f64; 32];
        for y in 0..m.height {
            for x in 0..m.width {
                let wgt = luminance(m.texels[(y * m.width + x) as usize]) as f64 * m.texel_solid_angle(y);
                expected[(y * 4 / m.height) as usize * 8 + (x * 8 / m.width) as usize] += wgt / d.total() * n as f64;
            }
        }
        let chi2: f64 =
            counts.iter().zip(&expected).filter(|(_, e)| **e > 5.0).map(|(c, e)| (c - e) * (c - e) / e).sum();
        // 31 degrees of freedom: the 99.9% quantile is 61.1.
        assert!(chi2 < 61.1, "chi-square {chi2}");
    }

    #[test]
    fn single_direction_densities_integrate_to_one_and_match_the_draws() {
        // The density integrates to one over the sphere (a fine midpoint rule in (s, t)), and
        // the mean of L / pdf over draws is the map's integral (the estimator is unbiased).
        let m = test_map();
        let d = LightDistribution::new(&m);
        let (ns, nt) = (1024, 512);
        let mut total = 0.0;
        for j in 0..nt {
            let t = (j as f64 + 0.5) / nt as f64;
            let omega =
                std::f64::consts::TAU / ns as f64 * std::f64::consts::PI / nt as f64 * (t * std::f64::consts::PI).sin();
            for i in 0..ns {
                total += d.pdf(&m, m.direction((i as f64 + 0.5) / ns as f64, t)) * omega;
            }
        }
        assert!((total - 1.0).abs() < 2e-3, "the density integrates to {total}");
        let n = 1 << 16;
        let mut sum = DVec3::ZERO;
        for i in 0..n {
            let (a, b) = sobol_02(i, (0x1234_5678, 0x9abc_def0));
            let (dir, pdf) = d.sample_dir(&m, (a, b)).expect("a direction");
            assert!((pdf - d.pdf(&m, dir)).abs() <= 1e-12 * pdf);
            sum += m.radiance(dir).as_dvec3() / pdf;
        }
        let exact = m.integral();
        let mean = sum / n as f64;
        assert!((mean - exact).length() < 0.01 * exact.length(), "{mean} vs {exact}");
    }

    #[test]
    fn any_prefix_is_a_consistent_coarser_set() {
        let m = test_map();
        let d = LightDistribution::new(&m);
        let (n, k) = (1024, 64);
        let full = d.samples(&m, n, 0, n, 3);
        let coarse = d.samples(&m, k, 0, k, 3);
        for (a, b) in full.iter().zip(&coarse) {
            assert!((a.dir - b.dir).length() < 1e-15);
            assert!((a.power * (n / k) as f64 - b.power).length() < 1e-9 * b.power.length());
        }
        // Irradiance on a few normals from the first k, scaled, approaches the full set's.
        let irr = |s: &[LightSample], scale: f64, nrm: DVec3| -> f64 {
            s.iter().map(|x| x.power.y * x.dir.dot(nrm).max(0.0)).sum::<f64>() * scale
        };
        for nrm in [DVec3::Y, DVec3::X, DVec3::new(0.3, 0.5, -0.8).normalize()] {
            let e_full = irr(&full, 1.0, nrm);
            let e_k = irr(&full[..256], 4.0, nrm);
            assert!((e_k - e_full).abs() < 0.1 * e_full, "normal {nrm}: {e_k} vs {e_full}");
        }
    }
}
