//! Reproducible sample positions: hashes and scrambled low-discrepancy sequences keyed by
//! pixel and sample index, so an image is bit-identical for any number of threads, as in
//! pbrt-v4.

/// A 64-bit mix (the SplitMix64 finaliser, Steele et al. 2014).
#[inline(always)]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Point `i` of the 2D Sobol sequence (a (0, 2)-sequence in base 2) as 32-bit binary
/// fractions: the van der Corput radical inverse and the second Sobol dimension, whose
/// direction numbers are the rows of Pascal's triangle mod 2. Every aligned block of `2^m`
/// consecutive points is a (0, m, 2)-net: one point in each of the `2^m` elementary
/// intervals of every shape.
#[inline]
pub fn sobol_02_bits(i: u32) -> (u32, u32) {
    let (mut b, mut v, mut k) = (0u32, 1u32 << 31, i);
    while k != 0 {
        if k & 1 == 1 {
            b ^= v;
        }
        k >>= 1;
        v ^= v >> 1;
    }
    (i.reverse_bits(), b)
}

/// A nested uniform (Owen) scramble of the binary fraction `x`: every digit is flipped by a
/// hash of `seed` and the digits above it, so nets stay nets and the points are otherwise
/// uniformly random (Burley 2020, "Practical Hash-based Owen Scrambling", JCGT 9(4), with the
/// Laine-Karras permutation on the reversed bits).
#[inline]
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    let mut v = x.reverse_bits();
    v = v.wrapping_add(seed);
    v ^= v.wrapping_mul(0x6c50_b47c);
    v ^= v.wrapping_mul(0xb82f_1e52);
    v ^= v.wrapping_mul(0xc7af_e638);
    v ^= v.wrapping_mul(0x8d22_f6e6);
    v.reverse_bits()
}

/// Point `i` of a 2D Sobol sequence shuffled and Owen-scrambled by `seed` (Burley 2020),
/// in `[0, 1)^2`: the first `2^m` points of any seed are a (0, m, 2)-net, so a pixel's first
/// 4 samples fall one in each quarter of it, its first 16 one in each 4 x 4 cell, while
/// different seeds (pixels) are independent.
#[inline]
pub fn owen_sobol_2d(i: u32, seed: u64) -> (f64, f64) {
    let h = mix64(seed);
    let (a, b) = sobol_02_bits(owen_scramble(i, h as u32));
    let (s0, s1) = ((h >> 32) as u32, mix64(h) as u32);
    let f = |x: u32| x as f64 * (1.0 / 4_294_967_296.0);
    (f(owen_scramble(a, s0)), f(owen_scramble(b, s1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether the `2^m` points `pts` have one point in each elementary interval of every
    /// shape `2^a x 2^(m - a)`.
    fn is_02_net(pts: &[(f64, f64)]) -> bool {
        let m = pts.len().trailing_zeros();
        (0..=m).all(|a| {
            let (nx, ny) = (1usize << a, 1usize << (m - a));
            let mut seen = vec![false; pts.len()];
            pts.iter().all(|&(x, y)| {
                let cell = (y * ny as f64) as usize * nx + (x * nx as f64) as usize;
                !std::mem::replace(&mut seen[cell], true)
            })
        })
    }

    #[test]
    fn every_power_of_two_prefix_of_a_scrambled_pixel_sequence_is_a_net() {
        for seed in 0..200u64 {
            let pts: Vec<(f64, f64)> = (0..64).map(|i| owen_sobol_2d(i, seed)).collect();
            for m in 0..=6 {
                assert!(is_02_net(&pts[..1 << m]), "seed {seed}: the first {} points", 1 << m);
            }
            assert!(pts.iter().all(|&(x, y)| (0.0..1.0).contains(&x) && (0.0..1.0).contains(&y)));
        }
    }

    #[test]
    fn scrambled_sequences_of_different_pixels_are_uniform_and_differ() {
        // The first point over many seeds is uniform in the square (a 4 x 4 histogram within
        // 5 standard deviations), and two seeds never share their first 16 points.
        let n = 16_000;
        let mut counts = [0u32; 16];
        for seed in 0..n {
            let (x, y) = owen_sobol_2d(0, seed);
            counts[(y * 4.0) as usize * 4 + (x * 4.0) as usize] += 1;
        }
        let (mean, sd) = (n as f64 / 16.0, (n as f64 / 16.0 * 15.0 / 16.0).sqrt());
        assert!(counts.iter().all(|&c| (c as f64 - mean).abs() < 5.0 * sd), "{counts:?}");
        let a: Vec<_> = (0..16).map(|i| owen_sobol_2d(i, 1)).collect();
        let b: Vec<_> = (0..16).map(|i| owen_sobol_2d(i, 2)).collect();
        assert!(a.iter().zip(&b).all(|(p, q)| p != q));
    }
}
