//! The path tracer's random numbers: for sample `i` of pixel `(x, y)`, dimension pair `d`
//! of the path is point `i` of the pixel's own Owen-scrambled Sobol sequence seeded by
//! `(x, y, d)` (pbrt-v4's padded Sobol sampler, with Burley 2020's hashed scrambling): every
//! dimension pair is stratified over a pixel's samples, the pairs are independent of each
//! other, and the numbers depend on nothing but (pixel, sample index, dimension), so any
//! thread or worker draws the same bits.

use crate::sampling::{mix64, owen_sobol_2d};

/// The 2D points one path vertex draws, in this order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexSamples {
    /// Places the environment light sample.
    pub light: (f64, f64),
    /// Places the scattered direction.
    pub direction: (f64, f64),
    /// `.0` picks the lobe, `.1` decides Russian roulette.
    pub choice: (f64, f64),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathSampler {
    pixel: u64,
    index: u32,
    dim: u32,
}

impl PathSampler {
    /// The sampler of sample `index` of pixel `(x, y)`, at its first dimension.
    pub fn new(x: u32, y: u32, index: u32) -> Self {
        // A seed family apart from the camera jitter's (`((x << 32) | y)` unmixed).
        let pixel = mix64((((x as u64) << 32) | y as u64) ^ 0x7061_7468_5f74_7261);
        Self { pixel, index, dim: 0 }
    }

    /// The next dimension pair.
    #[inline]
    pub fn next_2d(&mut self) -> (f64, f64) {
        self.dim += 1;
        owen_sobol_2d(self.index, self.pixel ^ mix64(self.dim as u64))
    }

    /// The next vertex's three pairs.
    #[inline]
    pub fn vertex(&mut self) -> VertexSamples {
        VertexSamples { light: self.next_2d(), direction: self.next_2d(), choice: self.next_2d() }
    }

    /// A seed for what a vertex picks by hashing (a BTF's texel), unique to this sample and
    /// dimension.
    #[inline]
    pub fn seed(&self) -> u64 {
        mix64(self.pixel ^ ((self.index as u64) << 32) ^ self.dim as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_depend_on_pixel_sample_and_dimension_alone() {
        let mut a = PathSampler::new(3, 7, 11);
        let mut b = PathSampler::new(3, 7, 11);
        let (va, vb) = (a.vertex(), b.vertex());
        assert_eq!(va, vb);
        assert_ne!(va.light, va.direction);
        assert_ne!(PathSampler::new(3, 7, 12).vertex(), vb);
        assert_ne!(PathSampler::new(7, 3, 11).vertex(), vb);
        // Each dimension pair of a pixel's first 16 samples falls one in each 4 x 4 cell.
        for d in 0..6 {
            let mut seen = [false; 16];
            for i in 0..16 {
                let mut s = PathSampler::new(5, 9, i);
                let p = (0..=d).map(|_| s.next_2d()).last().expect("a point");
                let c = (p.1 * 4.0) as usize * 4 + (p.0 * 4.0) as usize;
                assert!(!std::mem::replace(&mut seen[c], true), "dimension {d}, sample {i}");
            }
        }
    }
}
