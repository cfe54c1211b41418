//! Bidirectional texture functions (paper section 5): measured-like materials whose texture
//! changes with the light and view directions.
//!
//! - [`directions`]: the UBO2003 sampling, 81 directions on six theta rings.
//! - [`microgeometry`] and [`measure`]: the project's own "measurements", procedural height
//!   fields (leather, cloth, lacquered wood, structured plastic) rendered for all 81 x 81
//!   pairs into a [`measure::RawBtf`], with exact ground truth between samples
//!   ([`measure::ground_truth`]).
//! - [`compress`]: clustered PCA (Müller et al. 2003) into a [`compressed::Btf`], the form
//!   the renderer shades with and [`file`] stores (`.btf`, versioned).
//! - [`interpolate`]: the schemes that reconstruct values between the sampled directions
//!   (nearest, the paper's quadrilinear, barycentric over a Delaunay triangulation), each as
//!   taps that [`compressed::Btf::lookup`] decompresses once per direction pair.
//! - [`surface`]: the BTF at a hit point, with texture coordinates and a tangent frame.

pub mod compress;
pub mod compressed;
pub mod directions;
pub mod file;
pub mod interpolate;
pub mod measure;
pub mod microgeometry;

pub use compress::{CompressSettings, compress};
pub use compressed::Btf;
pub use interpolate::{Role, Scheme};
pub use microgeometry::MaterialKind;

/// Bump when the micro-geometry, the measurement or the compression changes what
/// [`generate`] makes (caches of generated BTFs name it).
pub const GENERATOR_VERSION: u32 = 2;

/// `n` random (incident, outgoing) pairs of unit local directions, uniform in solid angle
/// over the hemisphere up to 88 degrees (so some beyond the 75-degree ring): the off-sample
/// directions the speed and error surveys of the schemes use (bench, inspector).
pub fn random_pairs(n: usize, seed: u64) -> Vec<(glam::DVec3, glam::DVec3)> {
    let unit = |k: u64| (crate::sampling::mix64(seed ^ k) >> 11) as f64 / (1u64 << 53) as f64;
    let cos_max = 88f64.to_radians().cos();
    let dir = |k: u64| {
        let z = cos_max + unit(k) * (1.0 - cos_max);
        let phi = unit(k ^ 0x9e37_79b9) * std::f64::consts::TAU;
        let r = (1.0 - z * z).sqrt();
        glam::DVec3::new(r * phi.cos(), r * phi.sin(), z)
    };
    (0..n as u64).map(|k| (dir(2 * k + 1), dir(2 * k + 2))).collect()
}

/// Measures `kind` on a `size x size` tile and compresses it.
pub fn generate(kind: MaterialKind, size: usize, settings: &CompressSettings) -> Btf {
    let geo = microgeometry::MicroGeometry::new(kind, size, size);
    compress(&measure::RawBtf::measure(&geo), settings, Some(kind))
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::directions::{DIRECTIONS, RING_STEP, angles, to_vector};
    use super::interpolate::taps;
    use super::measure::RawBtf;
    use super::microgeometry::MicroGeometry;
    use super::*;

    fn small() -> (RawBtf, Btf) {
        let raw = RawBtf::measure(&MicroGeometry::new(MaterialKind::Leather, 3, 2));
        let btf = compress(&raw, &CompressSettings { clusters: 2, components: 6, iterations: 6, reassign: 1 }, None);
        (raw, btf)
    }

    fn at(btf: &Btf, scheme: Scheme, texel: usize, i: (f64, f64), o: (f64, f64)) -> DVec3 {
        btf.lookup(texel, &taps(scheme, i.0, i.1, Role::Incident), &taps(scheme, o.0, o.1, Role::Outgoing))
    }

    #[test]
    fn every_scheme_reproduces_stored_values_at_sample_pairs() {
        let (_, btf) = small();
        for scheme in Scheme::ALL {
            for t in 0..btf.texels() {
                for (i, o) in [(0, 0), (3, 80), (20, 45), (57, 57), (80, 1), (44, 12)] {
                    let (_, ti, pi) = angles(i);
                    let (_, to, po) = angles(o);
                    let v = at(&btf, scheme, t, (ti, pi), (to, po));
                    let s = btf.stored(t, i, o);
                    assert!(
                        (v - s).abs().max_element() <= 1e-6 * s.abs().max_element().max(1e-3),
                        "{scheme:?} {t} ({i}, {o}): {v} vs {s}"
                    );
                }
            }
        }
    }

    #[test]
    fn stochastic_texel_choice_has_the_bilinear_weights() {
        let btf = compress(
            &RawBtf::measure(&MicroGeometry::new(MaterialKind::Flat, 4, 3)),
            &CompressSettings { clusters: 1, components: 1, iterations: 1, reassign: 1 },
            None,
        );
        // (s, t) between texels (1, 2), (2, 2), (1, 0), (2, 0): the t direction wraps.
        let (s, t): (f64, f64) = (0.3 * 0.25 + 0.375, 1.0 - 0.4 / 3.0);
        let (x, y) = (s * 4.0 - 0.5, t * 3.0 - 0.5);
        let (fx, fy) = (x - x.floor(), y - y.floor());
        let mut count = std::collections::HashMap::new();
        let n = 100_000;
        for k in 0..n {
            *count.entry(btf.texel_stochastic(s, t, (k as f64 + 0.5) / n as f64)).or_insert(0usize) += 1;
        }
        let want = [(9, (1.0 - fx) * (1.0 - fy)), (10, fx * (1.0 - fy)), (1, (1.0 - fx) * fy), (2, fx * fy)];
        assert_eq!(count.len(), 4, "{count:?}");
        for (texel, w) in want {
            let got = count.get(&texel).copied().unwrap_or(0) as f64 / n as f64;
            assert!((got - w).abs() < 1e-3, "texel {texel}: {got} vs {w} ({count:?})");
        }
    }

    #[test]
    fn interpolation_is_continuous_across_rings_and_the_azimuth_seam() {
        let (_, btf) = small();
        let eps = 1e-7;
        for scheme in [Scheme::Quadrilinear, Scheme::Barycentric] {
            for t in 0..btf.texels() {
                let o = (0.4, 1.3);
                // Ring boundaries (and 75 degrees, where the incident fade starts).
                for ring in 1..=5 {
                    let th = ring as f64 * RING_STEP;
                    for phi in [0.1, 1.0, 2.5, 4.0, 6.0] {
                        let a = at(&btf, scheme, t, (th - eps, phi), o);
                        let b = at(&btf, scheme, t, (th + eps, phi), o);
                        assert!((a - b).abs().max_element() < 1e-4, "{scheme:?} ring {ring} phi {phi}: {a} vs {b}");
                        let a = at(&btf, scheme, t, o, (th - eps, phi));
                        let b = at(&btf, scheme, t, o, (th + eps, phi));
                        assert!((a - b).abs().max_element() < 1e-4, "{scheme:?} outgoing ring {ring}");
                    }
                }
                // The seam: phi just below 2 pi and just above 0, on and between rings.
                for th in [0.1, 0.3, 0.5, 0.8, 1.1, 1.35, 1.45] {
                    let a = at(&btf, scheme, t, (th, std::f64::consts::TAU - eps), o);
                    let b = at(&btf, scheme, t, (th, eps), o);
                    assert!((a - b).abs().max_element() < 1e-4, "{scheme:?} seam at theta {th}: {a} vs {b}");
                }
                // Near the pole every azimuth meets the same value.
                let p0 = at(&btf, scheme, t, (1e-9, 0.0), o);
                let p1 = at(&btf, scheme, t, (1e-9, 3.0), o);
                assert!((p0 - p1).abs().max_element() < 1e-5);
            }
        }
    }

    #[test]
    fn quadrilinear_is_closer_to_ground_truth_than_nearest() {
        let geo = MicroGeometry::new(MaterialKind::Cloth, 2, 2);
        let raw = RawBtf::measure(&geo);
        let btf = compress(&raw, &CompressSettings { clusters: 1, components: 4, iterations: 1, reassign: 1 }, None);
        let (mut e_near, mut e_quad) = (0.0, 0.0);
        for k in 0..60 {
            let f = |s: f64| (crate::sampling::mix64(k * 4 + s as u64) >> 11) as f64 / (1u64 << 53) as f64;
            let (ti, pi) = (f(0.0) * 1.3, f(1.0) * std::f64::consts::TAU);
            let (to, po) = (f(2.0) * 1.3, f(3.0) * std::f64::consts::TAU);
            let g = measure::ground_truth(&geo, 0, 1, to_vector(ti, pi), to_vector(to, po));
            e_near += (at(&btf, Scheme::Nearest, 2, (ti, pi), (to, po)) - g).length_squared();
            e_quad += (at(&btf, Scheme::Quadrilinear, 2, (ti, pi), (to, po)) - g).length_squared();
        }
        assert!(e_quad < e_near, "quadrilinear {e_quad} vs nearest {e_near}");
        assert_eq!(DIRECTIONS, 81);
    }
}
pub mod surface;
