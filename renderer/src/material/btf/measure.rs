//! "Measuring" a BTF by rendering micro-geometry: for each texel and each (incident,
//! outgoing) pair, orthographic rays from the outgoing direction through points of the
//! texel on the reference plane (masking: the first surface hit is seen), lit by a
//! directional light from the incident direction with shadow rays (shadowing), plus one
//! bounce of diffuse interreflection. [`ground_truth`] runs the same estimator at any pair,
//! so it is exact ground truth between the samples: at a sample pair it equals the table.
//!
//! Values are cosine weighted (BRDF times cos theta_i) in reflectance-factor units: a flat
//! white Lambertian reads `cos theta_i` (the measured convention of calibrating against a
//! white standard; the renderer's BRDF is the value over pi).

use glam::DVec3;
use rayon::prelude::*;

use super::directions::{DIRECTIONS, PAIRS, vectors};
use super::interpolate::Taps;
use super::microgeometry::{MicroGeometry, MicroHit};
use crate::sampling::mix64;

/// Primary rays per texel (2 x 2, jittered) and interreflection rays per primary hit.
pub const PRIMARY: usize = 4;
pub const BOUNCES: usize = 4;
/// Floats per texel: 81 x 81 pairs x RGB.
pub const TEXEL_LEN: usize = PAIRS * 3;

/// An uncompressed BTF: `width x height` texels, each 81 x 81 RGB values (incident-major:
/// `values[((texel * 81 + i) * 81 + o) * 3 + c]`, texel `y * width + x`).
#[derive(Clone, Debug, PartialEq)]
pub struct RawBtf {
    pub width: usize,
    pub height: usize,
    pub values: Vec<f32>,
}

impl RawBtf {
    pub fn texels(&self) -> usize {
        self.width * self.height
    }

    /// One texel's apparent BRDF (81 x 81 x RGB).
    pub fn texel(&self, t: usize) -> &[f32] {
        &self.values[t * TEXEL_LEN..(t + 1) * TEXEL_LEN]
    }

    pub fn value(&self, texel: usize, i: usize, o: usize) -> DVec3 {
        let k = texel * TEXEL_LEN + (i * DIRECTIONS + o) * 3;
        DVec3::new(self.values[k] as f64, self.values[k + 1] as f64, self.values[k + 2] as f64)
    }

    /// The value interpolated by taps over the uncompressed table (the interpolation error
    /// alone, without the compression's).
    pub fn lookup(&self, texel: usize, ti: &Taps, to: &Taps) -> DVec3 {
        let mut c = DVec3::ZERO;
        for (i, wi) in ti.iter() {
            for (o, wo) in to.iter() {
                c += self.value(texel, i, o) * (wi * wo) as f64;
            }
        }
        c
    }

    /// Renders every texel of `geo` for all 6,561 direction pairs (in parallel).
    pub fn measure(geo: &MicroGeometry) -> RawBtf {
        let mut values = vec![0f32; geo.width * geo.height * TEXEL_LEN];
        let dirs = vectors();
        values.par_chunks_mut(TEXEL_LEN).enumerate().for_each(|(t, out)| {
            let (tx, ty) = (t % geo.width, t / geo.width);
            for (o, wo) in dirs.iter().enumerate() {
                let view = View::new(geo, tx, ty, *wo);
                for (i, wi) in dirs.iter().enumerate() {
                    let v = view.value(geo, *wi);
                    let k = (i * DIRECTIONS + o) * 3;
                    out[k..k + 3].copy_from_slice(&v.as_vec3().to_array());
                }
            }
        });
        RawBtf { width: geo.width, height: geo.height, values }
    }
}

/// What the texel shows from one outgoing direction: its primary hits and, for each, the
/// points its interreflection rays reach (independent of the light).
struct View {
    wo: DVec3,
    hits: Vec<(MicroHit, Vec<(MicroHit, DVec3)>)>,
}

/// Uniform in `[0, 1)` from a key.
fn unit(key: u64) -> f64 {
    (mix64(key) >> 11) as f64 / (1u64 << 53) as f64
}

impl View {
    fn new(geo: &MicroGeometry, tx: usize, ty: usize, wo: DVec3) -> View {
        let wo = DVec3::new(wo.x, wo.y, wo.z.max(0.02)).normalize();
        let margin = 0.01 * (geo.h_max - geo.h_min) + 1e-9;
        let lift = (geo.h_max - geo.h_ref + margin) / wo.z;
        let mut hits = Vec::with_capacity(PRIMARY);
        let key = ((ty as u64) << 32 | tx as u64) * 8;
        for k in 0..PRIMARY {
            // 2 x 2 strata, jittered by a fixed per-texel pattern.
            let jx = ((k % 2) as f64 + 0.25 + 0.5 * unit(key + k as u64)) * 0.5;
            let jy = ((k / 2) as f64 + 0.25 + 0.5 * unit(key + k as u64 + 4)) * 0.5;
            let p = DVec3::new(tx as f64 + jx, ty as f64 + jy, geo.h_ref);
            let Some(h) = geo.march(p + wo * lift, -wo) else { continue };
            let mut bounce = Vec::with_capacity(BOUNCES);
            let (t, b) = crate::math::orthonormal_basis(h.n);
            let rot = unit(key ^ 0xb0b0 ^ k as u64) * std::f64::consts::TAU;
            for m in 0..BOUNCES {
                // Cosine-weighted directions, stratified in azimuth (Malley's method).
                let r = ((m as f64 + 0.5) / BOUNCES as f64).sqrt();
                let a = rot + std::f64::consts::TAU * (m as f64 * 0.618_033_988_75);
                let d = (t * (r * a.cos()) + b * (r * a.sin()) + h.n * (1.0 - r * r).sqrt()).normalize();
                if let Some(y) = geo.march(h.p + h.n * 1e-5 + d * 1e-5, d) {
                    bounce.push((y, d));
                }
            }
            hits.push((h, bounce));
        }
        View { wo, hits }
    }

    /// The texel's value for unit irradiance from `wi`.
    fn value(&self, geo: &MicroGeometry, wi: DVec3) -> DVec3 {
        if wi.z <= 0.0 {
            return DVec3::ZERO;
        }
        let mut sum = DVec3::ZERO;
        for (h, bounce) in &self.hits {
            sum += geo.direct(h, wi, self.wo);
            // One diffuse bounce: cosine-weighted rays, so the mean of the arriving
            // reflectance factor times the albedo.
            let arriving: DVec3 = bounce.iter().map(|(y, d)| geo.direct(y, wi, -*d)).sum();
            sum += h.albedo * arriving / BOUNCES as f64;
        }
        // Rays that miss (none for a height field seen from above) count as black.
        sum / PRIMARY as f64
    }
}

/// The BTF value of texel `(tx, ty)` for any incident and outgoing local directions (unit,
/// z up): the same estimator as [`RawBtf::measure`].
pub fn ground_truth(geo: &MicroGeometry, tx: usize, ty: usize, wi: DVec3, wo: DVec3) -> DVec3 {
    View::new(geo, tx, ty, wo).value(geo, wi)
}

#[cfg(test)]
mod tests {
    use super::super::directions::angles;
    use super::super::microgeometry::MaterialKind;
    use super::*;

    #[test]
    fn flat_lambertian_measures_albedo_times_cos_theta_i() {
        let geo = MicroGeometry::new(MaterialKind::Flat, 2, 2);
        let raw = RawBtf::measure(&geo);
        for t in 0..raw.texels() {
            for i in 0..DIRECTIONS {
                let (_, theta_i, _) = angles(i);
                for o in (0..DIRECTIONS).step_by(7) {
                    let v = raw.value(t, i, o);
                    let want = MaterialKind::FLAT_ALBEDO * theta_i.cos();
                    assert!((v - want).abs().max_element() < 1e-6, "texel {t}, pair ({i}, {o}): {v} vs {want}");
                }
            }
        }
    }

    #[test]
    fn ground_truth_equals_the_table_at_sample_pairs_and_grain_shadows_grazing_light() {
        let geo = MicroGeometry::new(MaterialKind::Leather, 4, 4);
        let dirs = vectors();
        let (tx, ty) = (1, 2);
        let mut raw = RawBtf { width: 1, height: 1, values: vec![0.0; TEXEL_LEN] };
        // Measure one texel through the public path on a 4 x 4 tile.
        let full = RawBtf::measure(&geo);
        raw.values.copy_from_slice(full.texel(ty * 4 + tx));
        for (i, o) in [(0, 0), (5, 40), (60, 70), (80, 3)] {
            let g = ground_truth(&geo, tx, ty, dirs[i], dirs[o]);
            assert!((g - raw.value(0, i, o)).abs().max_element() < 1e-6, "pair ({i}, {o})");
        }
        // Grain shadows light at 75 degrees more than a flat surface would: the mean
        // over the tile falls below albedo-weighted cos 75 times the normal-light mean.
        let mean = |i: usize| (0..16).map(|t| full.value(t, i, 0).x).sum::<f64>() / 16.0;
        let ratio = mean(57) / mean(0);
        assert!(ratio < 75f64.to_radians().cos(), "grazing/normal ratio {ratio}");
    }
}
