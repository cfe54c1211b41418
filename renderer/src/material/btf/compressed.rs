//! The compressed BTF the renderer shades with: per texel a cluster and PCA weights, per
//! cluster a mean and components for every direction pair. Look-ups combine the taps'
//! weights over the direction pairs and, by the linearity of PCA, blend the weights of
//! texels that share a cluster before decompressing once.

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

#[derive(Clone, Debug, PartialEq)]
pub struct Btf {
    pub width: usize,
    pub height: usize,
    pub clusters: usize,
    pub components: usize,
    /// Cluster of each texel (`y * width + x`).
    pub texel_cluster: Vec<u16>,
    /// Per texel `components + 1` weights; the first is 1 (for the cluster mean).
    pub texel_weights: Vec<f32>,
    /// Per cluster, per direction pair (`i * 81 + o`), `components + 1` RGB rows: the mean,
    /// then the components.
    pub basis: Vec<f32>,
    /// The micro-geometry it was measured from (ground truth can be re-rendered), if known.
    pub source: Option<MaterialKind>,
    pub stats: CompressionStats,
}

/// Components stored per texel beyond which [`Btf::lookup_filtered`] blends on the heap.
pub const MAX_STRIDE: usize = 64;

/// The tap pairs: product weight and pair index (`i * 81 + o`).
#[inline]
fn pairs<'a>(ti: &'a Taps, to: &'a Taps) -> impl Iterator<Item = (f32, usize)> + 'a {
    ti.iter().flat_map(move |(i, wi)| to.iter().map(move |(o, wo)| (wi * wo, i * DIRECTIONS + o)))
}

/// `sum_k w_k acc_k` over RGB rows.
#[inline]
fn decompress(acc: &[f32], w: &[f32]) -> DVec3 {
    let mut c = [0f32; 3];
    for (k, x) in acc.chunks_exact(3).zip(w) {
        c[0] += k[0] * x;
        c[1] += k[1] * x;
        c[2] += k[2] * x;
    }
    DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64)
}

/// The pairs' rows of length `N` (`stride x 3`) summed by their weights, then decompressed.
#[inline]
fn combine<const N: usize>(base: &[f32], w: &[f32], ti: &Taps, to: &Taps) -> DVec3 {
    let mut acc = [0f32; N];
    for (g, pair) in pairs(ti, to) {
        if let Some(rows) = base.get(pair * N..(pair + 1) * N) {
            for k in 0..N {
                acc[k] += g * rows[k];
            }
        }
    }
    decompress(&acc, w)
}

impl Btf {
    pub fn stride(&self) -> usize {
        self.components + 1
    }

    pub fn texels(&self) -> usize {
        self.width * self.height
    }

    /// Bytes of the compressed data (cluster indices, weights, bases).
    pub fn bytes(&self) -> usize {
        self.texel_cluster.len() * 2 + (self.texel_weights.len() + self.basis.len()) * 4
    }

    /// Bytes of the raw BTF as RGB float triples.
    pub fn raw_bytes(&self) -> usize {
        self.texels() * TEXEL_LEN * 4
    }

    /// The texel at texture coordinates `(s, t)` (wrapping; one tile per unit).
    #[inline]
    pub fn texel_at(&self, s: f64, t: f64) -> usize {
        let x = ((s - s.floor()) * self.width as f64) as usize;
        let y = ((t - t.floor()) * self.height as f64) as usize;
        y.min(self.height - 1) * self.width + x.min(self.width - 1)
    }

    /// The value at one stored pair: `mean + sum_k w_k B_k`.
    pub fn stored(&self, texel: usize, i: usize, o: usize) -> DVec3 {
        let one = |k: usize| Taps { index: [k as u8, 0, 0, 0], weight: [1.0, 0.0, 0.0, 0.0], len: 1 };
        self.lookup(texel, &one(i), &one(o))
    }

    /// The interpolated value of texel `texel` for incident taps `ti` and outgoing taps `to`.
    #[inline]
    pub fn lookup(&self, texel: usize, ti: &Taps, to: &Taps) -> DVec3 {
        let s = self.stride();
        let w = &self.texel_weights[texel * s..(texel + 1) * s];
        self.lookup_weights(self.texel_cluster[texel] as usize, w, ti, to)
    }

    /// As [`Btf::lookup`] with explicit cluster and weights (a blend of texels' weights
    /// within one cluster is exact, PCA being linear). The tap pairs' weights are combined in
    /// the compressed domain first, `a = sum_j g_j B(pair_j)` over the `stride x 3` rows,
    /// and `a` is decompressed once, `sum_k w_k a_k`.
    #[inline]
    pub fn lookup_weights(&self, cluster: usize, w: &[f32], ti: &Taps, to: &Taps) -> DVec3 {
        let len = self.stride() * 3;
        let base = &self.basis[cluster * PAIRS * len..(cluster + 1) * PAIRS * len];
        // Fixed row lengths for the usual component counts, so the sums unroll into SIMD.
        match len {
            9 => combine::<9>(base, w, ti, to),
            15 => combine::<15>(base, w, ti, to),
            27 => combine::<27>(base, w, ti, to),
            51 => combine::<51>(base, w, ti, to),
            _ => {
                let mut acc = vec![0f32; len];
                for (g, pair) in pairs(ti, to) {
                    for (x, r) in acc.iter_mut().zip(&base[pair * len..(pair + 1) * len]) {
                        *x += g * r;
                    }
                }
                decompress(&acc, w)
            }
        }
    }

    /// Bilinear texture filtering at `(s, t)`: the four nearest texels, with the weights of
    /// those in one cluster blended before decompressing (one decompression per cluster).
    pub fn lookup_filtered(&self, s: f64, t: f64, ti: &Taps, to: &Taps) -> DVec3 {
        let (x, y) = (s * self.width as f64 - 0.5, t * self.height as f64 - 0.5);
        let (fx, fy) = (x - x.floor(), y - y.floor());
        let (w, h) = (self.width as i64, self.height as i64);
        let (x0, y0) = (x.floor() as i64, y.floor() as i64);
        let at = |dx: i64, dy: i64| ((y0 + dy).rem_euclid(h) * w + (x0 + dx).rem_euclid(w)) as usize;
        let texels = [
            (at(0, 0), (1.0 - fx) * (1.0 - fy)),
            (at(1, 0), fx * (1.0 - fy)),
            (at(0, 1), (1.0 - fx) * fy),
            (at(1, 1), fx * fy),
        ];
        let stride = self.stride();
        let mut done = [false; 4];
        let mut sum = DVec3::ZERO;
        let mut blend = [0f32; MAX_STRIDE];
        for k in 0..4 {
            if done[k] {
                continue;
            }
            let cluster = self.texel_cluster[texels[k].0];
            let mut heap;
            let w: &mut [f32] = if stride <= MAX_STRIDE {
                &mut blend[..stride]
            } else {
                heap = vec![0f32; stride];
                &mut heap
            };
            w.iter_mut().for_each(|x| *x = 0.0);
            for j in k..4 {
                let (t, a) = texels[j];
                if !done[j] && self.texel_cluster[t] == cluster {
                    done[j] = true;
                    let tw = &self.texel_weights[t * stride..(t + 1) * stride];
                    w.iter_mut().zip(tw).for_each(|(x, y)| *x += a as f32 * y);
                }
            }
            sum += self.lookup_weights(cluster as usize, w, ti, to);
        }
        sum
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
