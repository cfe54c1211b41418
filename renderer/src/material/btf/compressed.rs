//! The compressed BTF the renderer shades with: per texel a cluster and PCA weights, per
//! cluster a mean and components for every direction pair. Look-ups combine the taps'
//! weights over the direction pairs in the compressed domain and, by the linearity of PCA,
//! decompress once.

use glam::DVec3;

use super::directions::{DIRECTIONS, PAIRS};
use super::interpolate::Taps;
use super::measure::{RawBtf, TEXEL_LEN};
use super::microgeometry::MaterialKind;

/// Compression error against the raw BTF (values in reflectance-factor units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompressionStats {
    pub rms_error: f64,
    pub max_error: f64,
    /// Root mean square of the raw values, to read the errors against.
    pub rms_value: f64,
}

/// A clustered-PCA BTF with 16-bit bases. Row `k` of a cluster (`k = 0` the mean, then the
/// components) is stored as integers `q_k` in steps `s_k` (its largest magnitude over all
/// pairs and channels / 32767); a texel's weights carry the steps, `w'_k = w_k s_k`, so a
/// value is `sum_k w'_k q_k` with no step in the look-up.
#[derive(Clone, Debug, PartialEq)]
pub struct Btf {
    pub width: usize,
    pub height: usize,
    pub clusters: usize,
    pub components: usize,
    /// Cluster of each texel (`y * width + x`).
    pub texel_cluster: Vec<u16>,
    /// Per texel `components + 1` weights times their row's step in the texel's cluster
    /// (the first: the mean's step).
    pub texel_weights: Vec<f32>,
    basis: Basis,
    /// The micro-geometry it was measured from (ground truth can be re-rendered), if known.
    pub source: Option<MaterialKind>,
    pub stats: CompressionStats,
}

/// 16-bit values per cache line.
const LANES: usize = 32;
/// Cache lines per direction pair at most.
const MAX_LINES: usize = 4;
/// Principal components per cluster at most: a pair's rows fit in [`MAX_LINES`] lines.
pub const MAX_COMPONENTS: usize = MAX_LINES * LANES / 3 - 1;

/// One cache line of quantized basis values.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
struct Line([i16; LANES]);

/// The quantized bases as the look-up reads them: a pair's `stride x 3` values (`k * 3 +
/// channel`) zero-padded to whole, aligned cache lines (one line up to 9 components), so a
/// pair costs exactly `lines` line loads and the sums run over whole SIMD registers. Pairs
/// are outgoing-major (`o * 81 + i`): the light samples of one hit share its outgoing taps,
/// so their rows lie in four runs of 81 pairs (20 KB) rather than across the cluster.
#[derive(Clone, Debug, PartialEq)]
struct Basis {
    /// Values per pair (`stride x 3`) and lines per pair.
    len: usize,
    lines: usize,
    rows: Vec<Line>,
}

impl Basis {
    fn new(clusters: usize, stride: usize) -> Basis {
        let len = stride * 3;
        let lines = len.div_ceil(LANES).clamp(1, MAX_LINES);
        Basis { len, lines, rows: vec![Line([0; LANES]); clusters * PAIRS * lines] }
    }

    /// The first line of `(cluster, i, o)`.
    #[inline]
    fn at(&self, cluster: usize, i: usize, o: usize) -> usize {
        (cluster * PAIRS + o * DIRECTIONS + i) * self.lines
    }

    /// The slot of value `n` of the file layout (per cluster, per pair `i * 81 + o`, `len`
    /// values): its line and lane.
    fn slot(&self, n: usize) -> (usize, usize) {
        let (pair, k) = (n / self.len, n % self.len);
        let at = self.at(pair / PAIRS, pair % PAIRS / DIRECTIONS, pair % DIRECTIONS);
        (at + k / LANES, k % LANES)
    }

    /// From 16-bit values in the file layout.
    fn from_values(values: &[i16], clusters: usize, stride: usize) -> Basis {
        let mut b = Basis::new(clusters, stride);
        for (n, &q) in values.iter().enumerate().take(clusters * PAIRS * b.len) {
            let (line, lane) = b.slot(n);
            b.rows[line].0[lane] = q;
        }
        b
    }

    /// The 16-bit values in the file layout.
    fn values(&self, clusters: usize) -> Vec<i16> {
        (0..clusters * PAIRS * self.len).map(|n| self.slot(n)).map(|(line, lane)| self.rows[line].0[lane]).collect()
    }
}

/// `acc + a * b`, fused where the build targets FMA.
#[inline(always)]
fn mul_add(a: f32, b: f32, acc: f32) -> f32 {
    if cfg!(target_feature = "fma") { a.mul_add(b, acc) } else { acc + a * b }
}

/// One cluster's rows (`L` lines a pair, from `rows[0]` = pair `(0, 0)`) for the tap pairs,
/// summed by their weights, then decompressed once by the texel weights `w`:
/// `sum_k w_k sum_i wi_i sum_o wo_o q_k(i, o)`. The sum over `o` runs per incident tap, so
/// the dependent multiply-adds form chains of 4 + 4 rather than 16 (the look-up is bound by
/// that latency more than by its arithmetic). A fixed `L`: the sums unroll over whole SIMD
/// registers.
#[inline(always)]
fn combine<const L: usize>(rows: &[Line], w: &[f32], ti: &Taps, to: &Taps) -> DVec3 {
    if ti.len == 4 && to.len == 4 {
        // The quadrilinear case: fixed trip counts, unrolled.
        combine_taps::<L, 4, 4>(rows, w, ti, to)
    } else {
        combine_taps::<L, 0, 0>(rows, w, ti, to)
    }
}

/// [`combine`] over `NI x NO` tap pairs, or over the taps' own counts when those are 0.
#[inline(always)]
fn combine_taps<const L: usize, const NI: usize, const NO: usize>(
    rows: &[Line],
    w: &[f32],
    ti: &Taps,
    to: &Taps,
) -> DVec3 {
    let (ni, no) = (if NI > 0 { NI } else { ti.len as usize }, if NO > 0 { NO } else { to.len as usize });
    let mut acc = [[0f32; LANES]; L];
    for a in 0..ni.min(4) {
        let (i, wi) = (ti.index[a] as usize, ti.weight[a]);
        let mut part = [[0f32; LANES]; L];
        for b in 0..no.min(4) {
            let (o, wo) = (to.index[b] as usize, to.weight[b]);
            let at = (o * DIRECTIONS + i) * L;
            if let Some(r) = rows.get(at..at + L) {
                for (p, line) in part.iter_mut().zip(r) {
                    p.iter_mut().zip(&line.0).for_each(|(x, &q)| *x = mul_add(wo, q as f32, *x));
                }
            }
        }
        for (a, p) in acc.iter_mut().zip(&part) {
            a.iter_mut().zip(p).for_each(|(x, &y)| *x = mul_add(wi, y, *x));
        }
    }
    // Two partial sums per channel, for the same reason.
    let mut c = [[0f32; 3]; 2];
    for (k, (a, &x)) in acc.as_flattened().chunks_exact(3).zip(w).enumerate() {
        for ch in 0..3 {
            c[k & 1][ch] = mul_add(a[ch], x, c[k & 1][ch]);
        }
    }
    DVec3::new((c[0][0] + c[1][0]) as f64, (c[0][1] + c[1][1]) as f64, (c[0][2] + c[1][2]) as f64)
}

impl Btf {
    /// A BTF from its clustered PCA: `weights` per texel (`components + 1`, the first 1),
    /// `basis` per cluster, per pair `i * 81 + o`, `(components + 1) x 3` values (the mean's
    /// RGB, then each component's). The bases are quantized to 16 bits here (see
    /// [`Btf::quantization_bound`]).
    pub fn from_pca(
        (width, height): (usize, usize),
        (clusters, components): (usize, usize),
        texel_cluster: Vec<u16>,
        mut weights: Vec<f32>,
        basis: &[f32],
        source: Option<MaterialKind>,
    ) -> Btf {
        let (stride, len) = (components + 1, (components + 1) * 3);
        let mut q = vec![0i16; clusters * PAIRS * len];
        let mut steps = vec![0f32; clusters * stride];
        for c in 0..clusters {
            let values = basis.get(c * PAIRS * len..(c + 1) * PAIRS * len).unwrap_or(&[]);
            for k in 0..stride {
                let row = |pair: usize| values.get(pair * len + k * 3..pair * len + k * 3 + 3).unwrap_or(&[]);
                let peak = (0..PAIRS).flat_map(row).fold(0f32, |m, x| m.max(x.abs()));
                let step = peak / 32767.0;
                steps[c * stride + k] = step;
                for pair in 0..PAIRS {
                    for (ch, &x) in row(pair).iter().enumerate() {
                        let v = if step > 0.0 { (x / step).round().clamp(-32767.0, 32767.0) } else { 0.0 };
                        q[(c * PAIRS + pair) * len + k * 3 + ch] = v as i16;
                    }
                }
            }
        }
        for (t, &c) in texel_cluster.iter().enumerate() {
            let step = steps.get(c as usize * stride..(c as usize + 1) * stride).unwrap_or(&[]);
            weights.iter_mut().skip(t * stride).take(stride).zip(step).for_each(|(w, s)| *w *= s);
        }
        let basis = Basis::from_values(&q, clusters, stride);
        let texel_weights = weights;
        let stats = CompressionStats::default();
        Btf { width, height, clusters, components, texel_cluster, texel_weights, basis, source, stats }
    }

    /// A BTF from its stored form: `texel_weights` as [`Btf::texel_weights`] holds them and
    /// the 16-bit bases in the file layout (as [`Btf::basis_values`] gives them).
    pub fn from_stored(
        (width, height): (usize, usize),
        (clusters, components): (usize, usize),
        texel_cluster: Vec<u16>,
        texel_weights: Vec<f32>,
        basis: &[i16],
        source: Option<MaterialKind>,
        stats: CompressionStats,
    ) -> Btf {
        let basis = Basis::from_values(basis, clusters, components + 1);
        Btf { width, height, clusters, components, texel_cluster, texel_weights, basis, source, stats }
    }

    /// The 16-bit bases: per cluster, per pair `i * 81 + o`, `(components + 1) x 3` values.
    pub fn basis_values(&self) -> Vec<i16> {
        self.basis.values(self.clusters)
    }

    /// An upper bound on the error the 16-bit bases add to any stored value: half a step
    /// per row, times the texel's weights, `sum_k |w'_k| / 2`, for the worst texel.
    pub fn quantization_bound(&self) -> f64 {
        let s = self.stride();
        self.texel_weights.chunks_exact(s).map(|w| w.iter().map(|x| 0.5 * x.abs() as f64).sum()).fold(0.0, f64::max)
    }

    pub fn stride(&self) -> usize {
        self.components + 1
    }

    pub fn texels(&self) -> usize {
        self.width * self.height
    }

    /// Bytes of the compressed data as held for look-ups (cluster indices, weights, bases
    /// with their padding).
    pub fn bytes(&self) -> usize {
        self.texel_cluster.len() * 2 + self.texel_weights.len() * 4 + self.basis.rows.len() * size_of::<Line>()
    }

    /// Bytes of the raw BTF as RGB float triples.
    pub fn raw_bytes(&self) -> usize {
        self.texels() * TEXEL_LEN * 4
    }

    /// The value at one stored pair: `sum_k w'_k q_k`.
    pub fn stored(&self, texel: usize, i: usize, o: usize) -> DVec3 {
        self.lookup(texel, &Taps::single(i), &Taps::single(o))
    }

    /// The interpolated value of texel `texel` for incident taps `ti` and outgoing taps `to`.
    /// The tap pairs' weights are combined in the compressed domain first, `a = sum_j g_j
    /// q(pair_j)` over the `stride x 3` rows of the texel's cluster, and `a` is decompressed
    /// once, `sum_k w'_k a_k`.
    #[inline]
    pub fn lookup(&self, texel: usize, ti: &Taps, to: &Taps) -> DVec3 {
        let s = self.stride();
        let w = &self.texel_weights[texel * s..(texel + 1) * s];
        let (b, cluster) = (&self.basis, self.texel_cluster[texel] as usize);
        let rows = b.rows.get(b.at(cluster, 0, 0)..b.at(cluster + 1, 0, 0)).unwrap_or(&[]);
        match b.lines {
            1 => combine::<1>(rows, w, ti, to),
            2 => combine::<2>(rows, w, ti, to),
            3 => combine::<3>(rows, w, ti, to),
            _ => combine::<MAX_LINES>(rows, w, ti, to),
        }
    }

    /// Stochastic bilinear texture filtering (Pharr et al. 2024, "Filtering after shading
    /// with stochastic texture filtering"): one of the four texels nearest `(s, t)`, picked
    /// with probability its bilinear weight by `u` in `[0, 1)`. Averaged over samples it is
    /// the bilinear filter, at the cost of one texel's decompression instead of up to four.
    pub fn texel_stochastic(&self, s: f64, t: f64, u: f64) -> usize {
        let (x, y) = (s * self.width as f64 - 0.5, t * self.height as f64 - 0.5);
        let (fx, fy) = (x - x.floor(), y - y.floor());
        // Split u into a choice in x, then a fresh uniform number for the choice in y.
        let (dx, u) = if u < 1.0 - fx { (0, u / (1.0 - fx)) } else { (1, (u - (1.0 - fx)) / fx) };
        let dy = i64::from(u >= 1.0 - fy);
        let (w, h) = (self.width as i64, self.height as i64);
        let (tx, ty) = ((x.floor() as i64 + dx).rem_euclid(w), (y.floor() as i64 + dy).rem_euclid(h));
        (ty * w + tx) as usize
    }

    /// RMS and maximum error of the reconstruction against `raw`.
    pub fn error_against(&self, raw: &RawBtf) -> CompressionStats {
        use rayon::prelude::*;
        let (sum2, max, val2) = (0..raw.texels())
            .into_par_iter()
            .map(|t| {
                let (mut s2, mut m, mut v2) = (0.0, 0.0f64, 0.0);
                for i in 0..DIRECTIONS {
                    for o in 0..DIRECTIONS {
                        let d = self.stored(t, i, o) - raw.value(t, i, o);
                        s2 += d.length_squared();
                        m = m.max(d.abs().max_element());
                        v2 += raw.value(t, i, o).length_squared();
                    }
                }
                (s2, m, v2)
            })
            .reduce(|| (0.0, 0.0, 0.0), |a, b| (a.0 + b.0, a.1.max(b.1), a.2 + b.2));
        let count = (raw.texels() * TEXEL_LEN).max(1) as f64;
        CompressionStats { rms_error: (sum2 / count).sqrt(), max_error: max, rms_value: (val2 / count).sqrt() }
    }
}
