//! Reproducible random numbers: every (pixel, sample index, dimension) has its own value,
//! so an image is bit-identical for any number of threads, as in pbrt-v4.

/// A 64-bit mix (the SplitMix64 finaliser, Steele et al. 2014).
#[inline(always)]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform value in `[0, 1)` for pixel `(x, y)`, sample `s` and dimension `dim`.
#[inline(always)]
pub fn sample_1d(x: u32, y: u32, s: u32, dim: u32) -> f64 {
    let key = ((x as u64) << 40) ^ ((y as u64) << 16) ^ ((s as u64) << 4) ^ dim as u64;
    let h = mix64(key.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ ((s as u64) << 48));
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}
