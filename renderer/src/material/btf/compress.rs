//! Clustered PCA compression of a BTF (Müller, Meseth and Klein 2003, "Compression and
//! real-time rendering of measured BTFs using local PCA"): each texel's apparent BRDF (81 x
//! 81 x RGB values) is a point in 19,683 dimensions; k-means groups the texels into clusters
//! and each cluster keeps its mean and its first principal components. A texel stores its
//! cluster and its weights; a value is `mean + sum_k w_k B_k` at one direction pair.
//!
//! PCA per cluster uses the Gram matrix of the centred members (the snapshot method): its
//! eigenvectors, by Jacobi rotations (small clusters) or subspace iteration with a
//! Rayleigh-Ritz step (large ones), give the components.

use rayon::prelude::*;

use super::compressed::{Btf, MAX_COMPONENTS};
use super::measure::{RawBtf, TEXEL_LEN};
use super::microgeometry::MaterialKind;
use crate::sampling::mix64;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompressSettings {
    /// Clusters (the paper: 32); at most the number of texels and 65,535.
    pub clusters: usize,
    /// Principal components per cluster (the paper: 8; at most [`MAX_COMPONENTS`]).
    pub components: usize,
    /// Lloyd iterations of k-means.
    pub iterations: usize,
    /// Rounds of reassigning texels to the cluster that reconstructs them best, each
    /// followed by the clusters' PCA again (Müller et al. 2003); 0: k-means clusters as they are.
    pub reassign: usize,
}

impl Default for CompressSettings {
    fn default() -> Self {
        Self { clusters: 32, components: 8, iterations: 12, reassign: 2 }
    }
}

fn dist2(a: &[f32], b: &[f32]) -> f64 {
    a.iter().zip(b).map(|(x, y)| ((x - y) as f64).powi(2)).sum()
}

/// k-means with k-means++ seeding (Arthur and Vassilvitskii 2007), deterministic.
fn kmeans(raw: &RawBtf, k: usize, iterations: usize) -> Vec<u16> {
    let n = raw.texels();
    let mut centres: Vec<Vec<f32>> = vec![raw.texel(0).to_vec()];
    let mut d2: Vec<f64> = (0..n).into_par_iter().map(|t| dist2(raw.texel(t), &centres[0])).collect();
    for c in 1..k {
        let total: f64 = d2.iter().sum();
        let pick = if total > 0.0 {
            let mut r = (mix64(c as u64 * 7919) >> 11) as f64 / (1u64 << 53) as f64 * total;
            d2.iter().position(|&d| {
                r -= d;
                r <= 0.0
            })
        } else {
            None
        };
        let t = pick.unwrap_or(c % n);
        centres.push(raw.texel(t).to_vec());
        let centre = &centres[c];
        d2.par_iter_mut().enumerate().for_each(|(s, d)| *d = d.min(dist2(raw.texel(s), centre)));
    }
    let mut assign = vec![0u16; n];
    for _ in 0..iterations {
        let next: Vec<u16> = (0..n)
            .into_par_iter()
            .map(|t| {
                let x = raw.texel(t);
                let mut best = (f64::INFINITY, 0);
                for (c, m) in centres.iter().enumerate() {
                    let d = dist2(x, m);
                    if d < best.0 {
                        best = (d, c);
                    }
                }
                best.1 as u16
            })
            .collect();
        let changed = next != assign;
        assign = next;
        let mut counts = vec![0usize; k];
        for c in centres.iter_mut() {
            c.iter_mut().for_each(|v| *v = 0.0);
        }
        let mut sums = vec![vec![0f64; TEXEL_LEN]; k];
        for (t, &c) in assign.iter().enumerate() {
            counts[c as usize] += 1;
            sums[c as usize].iter_mut().zip(raw.texel(t)).for_each(|(s, &x)| *s += x as f64);
        }
        for c in 0..k {
            if counts[c] == 0 {
                // An empty cluster restarts at the texel farthest from its centre.
                let far = (0..n)
                    .map(|t| (dist2(raw.texel(t), &centres[assign[t] as usize]), t))
                    .max_by(|a, b| a.0.total_cmp(&b.0))
                    .map_or(0, |x| x.1);
                centres[c] = raw.texel(far).to_vec();
            } else {
                centres[c] = sums[c].iter().map(|s| (s / counts[c] as f64) as f32).collect();
            }
        }
        if !changed {
            break;
        }
    }
    assign
}

/// Eigenvalues and eigenvectors (columns of `v`, row-major n x n) of symmetric `a` by
/// cyclic Jacobi rotations (Golub and Van Loan, 8.5), sorted by decreasing eigenvalue.
fn jacobi_eigen(mut a: Vec<f64>, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut v = vec![0.0; n * n];
    (0..n).for_each(|i| v[i * n + i] = 1.0);
    for _ in 0..60 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i * n + j].powi(2))
            .sum();
        let scale: f64 = (0..n).map(|i| a[i * n + i].powi(2)).sum::<f64>() + off;
        if off <= 1e-30 * scale.max(1e-300) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq.abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k * n + p], a[k * n + q]);
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p * n + k], a[q * n + k]);
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[k * n + p], v[k * n + q]);
                    v[k * n + p] = c * vkp - s * vkq;
                    v[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&x, &y| a[y * n + y].total_cmp(&a[x * n + x]));
    let values = order.iter().map(|&i| a[i * n + i]).collect();
    let mut vecs = vec![0.0; n * n];
    for (col, &i) in order.iter().enumerate() {
        for r in 0..n {
            vecs[r * n + col] = v[r * n + i];
        }
    }
    (values, vecs)
}

/// The leading `m` eigenpairs of the symmetric n x n `g`: all of them by Jacobi when n is
/// small, else subspace iteration followed by Rayleigh-Ritz. Vectors are n x m row-major.
fn leading_eigen(g: &[f64], n: usize, m: usize) -> (Vec<f64>, Vec<f64>) {
    if n <= 64 || m >= n {
        let (val, vec) = jacobi_eigen(g.to_vec(), n);
        let m = m.min(n);
        let cols = (0..n).flat_map(|r| (0..m).map(move |c| (r, c))).map(|(r, c)| vec[r * n + c]).collect();
        return (val[..m].to_vec(), cols);
    }
    let p = (m + 8).min(n);
    let mut q: Vec<f64> = (0..n * p).map(|k| (mix64(k as u64 + 17) >> 11) as f64 / (1u64 << 53) as f64 - 0.5).collect();
    let orthonormalise = |q: &mut Vec<f64>| {
        for c in 0..p {
            for prev in 0..c {
                let d: f64 = (0..n).map(|r| q[r * p + c] * q[r * p + prev]).sum();
                (0..n).for_each(|r| q[r * p + c] -= d * q[r * p + prev]);
            }
            let norm = (0..n).map(|r| q[r * p + c].powi(2)).sum::<f64>().sqrt();
            let norm = if norm > 1e-300 { norm } else { 1.0 };
            (0..n).for_each(|r| q[r * p + c] /= norm);
        }
    };
    let times = |q: &[f64]| -> Vec<f64> {
        (0..n * p).into_par_iter().map(|k| (0..n).map(|j| g[(k / p) * n + j] * q[j * p + k % p]).sum()).collect()
    };
    orthonormalise(&mut q);
    for _ in 0..60 {
        q = times(&q);
        orthonormalise(&mut q);
    }
    let gq = times(&q);
    let h: Vec<f64> = (0..p * p).map(|k| (0..n).map(|r| q[r * p + k / p] * gq[r * p + k % p]).sum()).collect();
    let (val, y) = jacobi_eigen(h, p);
    let m = m.min(p);
    let vecs = (0..n * m).map(|k| (0..p).map(|j| q[(k / m) * p + j] * y[j * p + k % m]).sum()).collect();
    (val[..m].to_vec(), vecs)
}

/// One cluster's PCA: its members, its rows in the interleaved layout (`(d / 3 * stride +
/// k) * 3 + d % 3` for value `d`, row 0 the mean) and per member `stride` weights (the
/// first 1).
struct ClusterPca {
    members: Vec<usize>,
    rows: Vec<f32>,
    weights: Vec<f32>,
}

fn cluster_pca(raw: &RawBtf, members: Vec<usize>, components: usize) -> ClusterPca {
    let stride = components + 1;
    let mut mean = vec![0f64; TEXEL_LEN];
    for &t in &members {
        mean.iter_mut().zip(raw.texel(t)).for_each(|(m, &x)| *m += x as f64);
    }
    let count = members.len().max(1) as f64;
    mean.iter_mut().for_each(|m| *m /= count);
    let centred: Vec<Vec<f64>> =
        members.iter().map(|&t| raw.texel(t).iter().zip(&mean).map(|(&x, m)| x as f64 - m).collect()).collect();
    let k = members.len();
    let mut gram = vec![0.0; k * k];
    for a in 0..k {
        for b in a..k {
            let d: f64 = centred[a].iter().zip(&centred[b]).map(|(x, y)| x * y).sum();
            gram[a * k + b] = d;
            gram[b * k + a] = d;
        }
    }
    let (val, vec) = if k > 0 { leading_eigen(&gram, k, components) } else { (Vec::new(), Vec::new()) };
    let m = val.len();
    // Component j: X^T v_j / sqrt(lambda_j) (unit length); texel weight: sqrt(lambda_j) v_j[t].
    let mut rows = vec![0f32; TEXEL_LEN * stride];
    let mut weights = vec![0f32; k * stride];
    let top = val.first().copied().unwrap_or(0.0).max(0.0);
    for (d, m) in mean.iter().enumerate() {
        rows[(d / 3 * stride) * 3 + d % 3] = *m as f32;
    }
    for j in 0..m.min(components) {
        let lambda = val[j];
        if !(lambda > 1e-12 * top && lambda > 0.0) {
            continue;
        }
        let s = lambda.sqrt();
        for d in 0..TEXEL_LEN {
            let b: f64 = (0..k).map(|t| centred[t][d] * vec[t * m + j]).sum::<f64>() / s;
            rows[(d / 3 * stride + j + 1) * 3 + d % 3] = b as f32;
        }
        for t in 0..k {
            weights[t * stride + j + 1] = (s * vec[t * m + j]) as f32;
        }
    }
    for t in 0..k {
        weights[t * stride] = 1.0;
    }
    ClusterPca { members, rows, weights }
}

/// The PCA of every cluster of `assign`.
fn all_pca(raw: &RawBtf, assign: &[u16], clusters: usize, components: usize) -> Vec<ClusterPca> {
    (0..clusters)
        .into_par_iter()
        .map(|c| cluster_pca(raw, (0..assign.len()).filter(|&t| assign[t] as usize == c).collect(), components))
        .collect()
}

/// A cluster's mean and unit components as contiguous vectors, for projections.
struct Subspace {
    mean: Vec<f32>,
    axes: Vec<Vec<f32>>,
}

impl Subspace {
    fn of(p: &ClusterPca, stride: usize) -> Subspace {
        let row = |k: usize| (0..TEXEL_LEN).map(|d| p.rows[(d / 3 * stride + k) * 3 + d % 3]).collect::<Vec<f32>>();
        Subspace { mean: row(0), axes: (1..stride).map(row).filter(|a| a.iter().any(|&x| x != 0.0)).collect() }
    }

    /// Squared distance from `x` to the affine subspace: `|x - m|^2 - sum_j ((x - m) . b_j)^2`.
    fn residual(&self, x: &[f32]) -> f64 {
        // Sums in f32 over chunks, then in f64: vectorized, and accurate enough to rank clusters.
        let mut y = [0f32; 243];
        let (mut r2, mut dots) = (0f64, vec![0f64; self.axes.len()]);
        for (c, chunk) in x.chunks(243).enumerate() {
            let at = c * 243;
            let y = &mut y[..chunk.len()];
            y.iter_mut().zip(chunk).zip(&self.mean[at..]).for_each(|((y, x), m)| *y = x - m);
            r2 += y.iter().map(|v| v * v).sum::<f32>() as f64;
            for (d, axis) in dots.iter_mut().zip(&self.axes) {
                *d += y.iter().zip(&axis[at..]).map(|(a, b)| a * b).sum::<f32>() as f64;
            }
        }
        r2 - dots.iter().map(|d| d * d).sum::<f64>()
    }
}

/// Compresses `raw` by clustered PCA. `source` names the micro-geometry it was measured from
/// (for ground truth later), if any.
pub fn compress(raw: &RawBtf, settings: &CompressSettings, source: Option<MaterialKind>) -> Btf {
    let n = raw.texels();
    let clusters = settings.clusters.clamp(1, n.min(u16::MAX as usize));
    let components = settings.components.min(MAX_COMPONENTS);
    let stride = components + 1;
    let mut assign = if clusters == 1 { vec![0u16; n] } else { kmeans(raw, clusters, settings.iterations) };
    let mut per_cluster = all_pca(raw, &assign, clusters, components);
    // Müller et al. 2003: move each texel to the cluster whose mean and components
    // reconstruct it best, then compute the PCA again; the total error never grows.
    for _ in 0..if clusters > 1 { settings.reassign } else { 0 } {
        let spaces: Vec<Subspace> = per_cluster.iter().map(|p| Subspace::of(p, stride)).collect();
        let next: Vec<u16> = (0..n)
            .into_par_iter()
            .map(|t| {
                let x = raw.texel(t);
                let own = assign[t] as usize;
                let mut best = (spaces[own].residual(x), own);
                let others = spaces.iter().enumerate().filter(|&(c, _)| c != own && !per_cluster[c].members.is_empty());
                for (c, s) in others {
                    let e = s.residual(x);
                    if e < best.0 {
                        best = (e, c);
                    }
                }
                best.1 as u16
            })
            .collect();
        if next == assign {
            break;
        }
        assign = next;
        per_cluster = all_pca(raw, &assign, clusters, components);
    }
    let mut basis = vec![0f32; clusters * TEXEL_LEN * stride];
    let mut weights = vec![0f32; n * stride];
    for (c, p) in per_cluster.into_iter().enumerate() {
        basis[c * TEXEL_LEN * stride..(c + 1) * TEXEL_LEN * stride].copy_from_slice(&p.rows);
        for (j, &t) in p.members.iter().enumerate() {
            weights[t * stride..(t + 1) * stride].copy_from_slice(&p.weights[j * stride..(j + 1) * stride]);
        }
    }
    let mut btf = Btf::from_pca((raw.width, raw.height), (clusters, components), assign, weights, &basis, source);
    btf.stats = btf.error_against(raw);
    btf
}

#[cfg(test)]
mod tests {
    use super::super::microgeometry::MicroGeometry;
    use super::*;

    #[test]
    fn pca_with_all_components_reconstructs_the_raw_btf() {
        let raw = RawBtf::measure(&MicroGeometry::new(MaterialKind::Cloth, 4, 3));
        // 12 texels in 3 clusters: at most 12 members, so 12 components are all of them.
        let btf = compress(&raw, &CompressSettings { clusters: 3, components: 12, iterations: 8, reassign: 1 }, None);
        let peak = raw.values.iter().fold(0f32, |a, &b| a.max(b.abs())) as f64;
        // Exact but for the 16-bit storage of the bases, whose bound is small.
        let bound = btf.quantization_bound();
        assert!(bound < 2e-4 * peak, "quantization bound {bound} of peak {peak}");
        assert!(
            btf.stats.max_error <= bound + 1e-6 * peak,
            "max error {} above the quantization bound {bound} (peak {peak})",
            btf.stats.max_error
        );
        // Fewer components lose something, and more components never lose more.
        let two = compress(&raw, &CompressSettings { clusters: 3, components: 2, iterations: 8, reassign: 1 }, None);
        let four = compress(&raw, &CompressSettings { clusters: 3, components: 4, iterations: 8, reassign: 1 }, None);
        assert!(two.stats.rms_error > 1e-4 * peak);
        assert!(four.stats.rms_error <= two.stats.rms_error * (1.0 + 1e-6));
    }

    #[test]
    fn reassigning_texels_to_their_best_cluster_never_loses_accuracy() {
        let raw = RawBtf::measure(&MicroGeometry::new(MaterialKind::Leather, 6, 6));
        let at = |reassign| {
            compress(&raw, &CompressSettings { clusters: 4, components: 2, iterations: 6, reassign }, None)
                .stats
                .rms_error
        };
        let (kmeans_only, refined) = (at(0), at(3));
        // Up to the 16-bit storage, which adds far less than this slack.
        assert!(refined <= kmeans_only * 1.001, "reassigned {refined} vs k-means {kmeans_only}");
    }

    #[test]
    fn subspace_iteration_finds_the_leading_eigenpairs() {
        // A 100 x 100 symmetric matrix with known spectrum 100 * 0.8^j (n > 64: iterative).
        let n = 100;
        let mut q: Vec<f64> = (0..n * n).map(|k| (mix64(k as u64) >> 11) as f64 / (1u64 << 53) as f64 - 0.5).collect();
        for c in 0..n {
            for p in 0..c {
                let d: f64 = (0..n).map(|r| q[r * n + c] * q[r * n + p]).sum();
                (0..n).for_each(|r| q[r * n + c] -= d * q[r * n + p]);
            }
            let norm = (0..n).map(|r| q[r * n + c].powi(2)).sum::<f64>().sqrt();
            (0..n).for_each(|r| q[r * n + c] /= norm);
        }
        let g: Vec<f64> = (0..n * n)
            .map(|k| (0..n).map(|j| q[(k / n) * n + j] * 100.0 * 0.8f64.powi(j as i32) * q[(k % n) * n + j]).sum())
            .collect();
        let (val, _) = leading_eigen(&g, n, 4);
        for (j, v) in val.iter().enumerate() {
            assert!((v - 100.0 * 0.8f64.powi(j as i32)).abs() < 1e-6, "eigenvalue {j}: {v}");
        }
    }
}
