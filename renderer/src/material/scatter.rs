//! Importance sampling of every shader's scattering, beside its evaluation in [`super::bsdf`]
//! (pbrt-v4's `BSDF::Sample_f` and `BSDF::PDF`): the path-traced integrator draws the next
//! direction with [`Bsdf::sample`] and weighs light samples against it with [`Bsdf::pdf`].
//!
//! Each shader is sampled by its own lobes: Lambert by the cosine (Malley's method on Shirley
//! and Chiu's concentric disk), Blinn-Phong lobes by their half vector (`cos^s` about the
//! normal, Walter et al. 2007 for the Jacobian `1 / (4 wo . h)`), car paint's clear coat, mirrors
//! and glass by their discrete Fresnel choices. A shader with several lobes picks one by an
//! estimate of its albedo and reports the mixture's density, so the weight
//! `direct(wi) / pdf(wi)` stays that of the whole shader (one-sample MIS over lobes, Veach 1997
//! section 9.2.4). Values come from [`Bsdf::direct`] and [`Bsdf::specular`]'s Fresnel terms:
//! nothing is evaluated twice in two ways.

use std::f64::consts::{PI, TAU};

use glam::DVec3;

use crate::material::bsdf::Bsdf;
use crate::material::optics::{fresnel_dielectric, reflect, refract, thin_pane};
use crate::math::orthonormal_basis;

/// One drawn direction: `weight` is `f (n . wi) / pdf` (what the path's throughput is
/// multiplied by), `pdf` the density per unit solid angle of the smooth lobes (including the
/// probability of choosing them), or for a `delta` lobe the probability of choosing it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScatterSample {
    pub wi: DVec3,
    pub weight: DVec3,
    pub pdf: f64,
    /// A perfectly specular lobe: no light sample could have found this direction.
    pub delta: bool,
    /// Refraction into or out of a solid medium (for Beer-Lambert absorption).
    pub transmits: bool,
}

/// Rec. 709 luminance, the scalar lobes are chosen by.
#[inline]
fn lum(c: DVec3) -> f64 {
    (0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z).max(0.0)
}

/// A point of the unit disk from `u` in `[0, 1)^2` (Shirley & Chiu 1997, concentric map).
#[inline]
fn concentric_disk(u: (f64, f64)) -> (f64, f64) {
    let (a, b) = (2.0 * u.0 - 1.0, 2.0 * u.1 - 1.0);
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let (r, theta) = if a.abs() > b.abs() {
        (a, std::f64::consts::FRAC_PI_4 * (b / a))
    } else {
        (b, std::f64::consts::FRAC_PI_2 - std::f64::consts::FRAC_PI_4 * (a / b))
    };
    (r * theta.cos(), r * theta.sin())
}

/// A cosine-distributed direction about unit `n` (Malley's method), density
/// [`cosine_pdf`].
#[inline]
pub fn cosine_hemisphere(n: DVec3, u: (f64, f64)) -> DVec3 {
    let (x, y) = concentric_disk(u);
    let z = (1.0 - x * x - y * y).max(0.0).sqrt();
    let (t, b) = orthonormal_basis(n);
    (t * x + b * y + n * z).normalize()
}

#[inline]
pub fn cosine_pdf(n: DVec3, wi: DVec3) -> f64 {
    n.dot(wi).max(0.0) / PI
}

/// A direction reflected about a half vector drawn with density `(s + 1) / (2 pi) cos^s`
/// about `n` (the Blinn-Phong lobe's own shape).
#[inline]
fn blinn_sample(n: DVec3, wo: DVec3, s: f64, u: (f64, f64)) -> DVec3 {
    let cos_h = u.0.powf(1.0 / (s + 1.0));
    let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
    let (sp, cp) = (TAU * u.1).sin_cos();
    let (t, b) = orthonormal_basis(n);
    let h = t * (sin_h * cp) + b * (sin_h * sp) + n * cos_h;
    h * (2.0 * wo.dot(h)) - wo
}

/// The density per unit solid angle of [`blinn_sample`]'s `wi`: the half vector's density
/// times `d omega_h / d omega_i = 1 / (4 wo . h)`.
#[inline]
fn blinn_pdf(n: DVec3, wo: DVec3, wi: DVec3, s: f64) -> f64 {
    let h = (wo + wi).normalize_or_zero();
    let (cos_h, wo_h) = (n.dot(h), wo.dot(h));
    if cos_h <= 0.0 || wo_h <= 0.0 {
        return 0.0;
    }
    (s + 1.0) / TAU * cos_h.powf(s) / (4.0 * wo_h)
}

/// A Blinn lobe's albedo, roughly, for choosing it: the bare lobe `(n . h)^s / pi` reflects
/// about `8 / (s + 8)` of a Lambertian (all of it at `s = 0`), the normalized one about all.
#[inline]
fn blinn_albedo(s: f64) -> f64 {
    (8.0 / (s + 8.0)).min(1.0)
}

/// Diffuse (cosine) and Blinn lobe mixed with probability `p_blinn` of the latter: a
/// direction from `(u, u_lobe)` and the mixture's density.
#[inline]
fn mixture_sample(n: DVec3, wo: DVec3, s: f64, p_blinn: f64, u: (f64, f64), u_lobe: f64) -> DVec3 {
    if u_lobe < p_blinn { blinn_sample(n, wo, s, u) } else { cosine_hemisphere(n, u) }
}

#[inline]
fn mixture_pdf(n: DVec3, wo: DVec3, wi: DVec3, s: f64, p_blinn: f64) -> f64 {
    let b = if p_blinn > 0.0 { p_blinn * blinn_pdf(n, wo, wi, s) } else { 0.0 };
    b + (1.0 - p_blinn) * cosine_pdf(n, wi)
}

/// Car paint's probability of following the coat, and of the flakes among the lobes below.
#[inline]
fn car_paint_choice(base: DVec3, flake: DVec3, coat: f64) -> Option<(f64, f64)> {
    let (kb, kf) = (lum(base), lum(flake));
    let below = (1.0 - coat) * (kb + kf);
    let total = coat + below;
    (total > 0.0).then(|| (coat / total, if kb + kf > 0.0 { kf / (kb + kf) } else { 0.0 }))
}

/// Phong's probability of the highlight lobe.
#[inline]
fn phong_choice(diffuse: DVec3, specular: DVec3, s: f64) -> Option<f64> {
    let (kd, ks) = (lum(diffuse), lum(specular) * blinn_albedo(s));
    (kd + ks > 0.0).then(|| ks / (kd + ks))
}

impl Bsdf {
    /// True where every lobe is perfectly specular (mirror, glass): light samples cannot
    /// reach it, and next-event estimation is skipped.
    pub fn is_delta(&self) -> bool {
        // BTFs are sampled at the hit ([`crate::material::btf::surface::BtfPoint::sample`]);
        // here, as the shaders that reflect nothing, they have no smooth lobe.
        !matches!(self, Bsdf::Phong { .. } | Bsdf::CarPaint { .. })
    }

    /// Draws the direction light arrives from, for light leaving towards unit `wo`; `n` is
    /// the unit shading normal on `wo`'s side, `front` whether that is the surface's outward
    /// side (solid glass: entering or leaving). `u` places the direction, `u_lobe` picks the
    /// lobe. `None`: nothing scatters (a black shader, or a drawn direction under the surface,
    /// whose contribution is zero).
    pub fn sample(&self, n: DVec3, wo: DVec3, front: bool, u: (f64, f64), u_lobe: f64) -> Option<ScatterSample> {
        let cos_o = n.dot(wo);
        if cos_o <= 0.0 {
            return None;
        }
        let delta = |wi: DVec3, weight: DVec3, pdf: f64, transmits: bool| {
            Some(ScatterSample { wi, weight, pdf, delta: true, transmits })
        };
        match *self {
            Bsdf::Phong { diffuse, specular, shininess } => {
                let p = phong_choice(diffuse, specular, shininess)?;
                self.smooth(n, wo, mixture_sample(n, wo, shininess, p, u, u_lobe))
            }
            Bsdf::CarPaint { base, flake, flake_shininess, coat_ior } => {
                let coat = fresnel_dielectric(cos_o, 1.0, coat_ior);
                let (pc, pf) = car_paint_choice(base, flake, coat)?;
                if u_lobe < pc {
                    return delta(reflect(-wo, n), DVec3::splat(coat / pc), pc, false);
                }
                let u2 = ((u_lobe - pc) / (1.0 - pc)).min(1.0 - f64::EPSILON);
                self.smooth(n, wo, mixture_sample(n, wo, flake_shininess, pf, u, u2))
            }
            Bsdf::Mirror { tint } => delta(reflect(-wo, n), tint, 1.0, false),
            Bsdf::Glass { ior, tint, thin: true } => {
                let (r, t) = thin_pane(cos_o, ior, tint);
                let (lr, lt) = (lum(r), lum(t));
                if lr + lt <= 0.0 {
                    return None;
                }
                let pr = lr / (lr + lt);
                if u_lobe < pr {
                    delta(reflect(-wo, n), r / pr, pr, false)
                } else {
                    delta(-wo, t / (1.0 - pr), 1.0 - pr, false)
                }
            }
            Bsdf::Glass { ior, thin: false, .. } => {
                let (n_i, n_t) = if front { (1.0, ior) } else { (ior, 1.0) };
                let f = fresnel_dielectric(cos_o, n_i, n_t);
                match refract(-wo, n, n_i / n_t) {
                    // Fresnel's choice: each branch carries F / F or (1 - F) / (1 - F).
                    Some(t) if u_lobe >= f => delta(t, DVec3::ONE, 1.0 - f, true),
                    _ => delta(reflect(-wo, n), DVec3::ONE, f, false),
                }
            }
            // BTFs (sampled at the hit) and shaders that reflect nothing here.
            _ => None,
        }
    }

    /// A draw `wi` of the smooth lobes as a sample: its weight is the whole shader's
    /// `direct / pdf`, the density that of every way [`Bsdf::sample`] could have drawn it.
    #[inline]
    fn smooth(&self, n: DVec3, wo: DVec3, wi: DVec3) -> Option<ScatterSample> {
        if n.dot(wi) <= 0.0 {
            return None;
        }
        let pdf = self.pdf(n, wo, wi);
        if !(pdf > 0.0) {
            return None;
        }
        let weight = self.direct(n, wo, wi) / pdf;
        Some(ScatterSample { wi, weight, pdf, delta: false, transmits: false })
    }

    /// The density per unit solid angle with which [`Bsdf::sample`] draws `wi` from its
    /// smooth lobes (delta lobes have none), including the probability of choosing them: what
    /// the power heuristic weighs a light sample's direction by.
    pub fn pdf(&self, n: DVec3, wo: DVec3, wi: DVec3) -> f64 {
        let cos_o = n.dot(wo);
        if cos_o <= 0.0 || n.dot(wi) <= 0.0 {
            return 0.0;
        }
        match *self {
            Bsdf::Phong { diffuse, specular, shininess } => {
                phong_choice(diffuse, specular, shininess).map_or(0.0, |p| mixture_pdf(n, wo, wi, shininess, p))
            }
            Bsdf::CarPaint { base, flake, flake_shininess, coat_ior } => {
                let coat = fresnel_dielectric(cos_o, 1.0, coat_ior);
                car_paint_choice(base, flake, coat)
                    .map_or(0.0, |(pc, pf)| (1.0 - pc) * mixture_pdf(n, wo, wi, flake_shininess, pf))
            }
            _ => 0.0,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::material::bsdf::tests::albedo;
    use crate::sampling::mix64;

    /// A reproducible uniform number from a counter.
    pub(crate) fn unit(k: u64) -> f64 {
        (mix64(k) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The 99.9% quantile of chi-square with `dof` degrees of freedom (Wilson & Hilferty
    /// 1931; within 0.5% of the exact value from 10 degrees of freedom up).
    pub(crate) fn chi2_999(dof: usize) -> f64 {
        let (k, z) = (dof as f64, 3.090_232);
        k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3)
    }

    /// The grid the chi-square tests bin directions in: `NT` bands of `cos theta` over the
    /// upper hemisphere of `+z` and `NP` of azimuth.
    pub(crate) const NT: usize = 16;
    pub(crate) const NP: usize = 32;

    pub(crate) fn cell(wi: DVec3) -> Option<usize> {
        if wi.z <= 0.0 {
            return None;
        }
        let t = ((wi.z * NT as f64) as usize).min(NT - 1);
        let p = ((wi.y.atan2(wi.x).rem_euclid(TAU) / TAU * NP as f64) as usize).min(NP - 1);
        Some(t * NP + p)
    }

    /// Chi-square of `counts` (the smooth draws of `n`, binned by [`cell`], and the delta
    /// draws last) against the expected numbers: `n` times the density integrated over each
    /// cell (a 16 x 16 midpoint rule in `(cos theta, phi)`), the rest of the probability the
    /// delta lobes'. Cells expecting fewer than 5 are pooled (pbrt-v4's test). Returns the
    /// statistic and its degrees of freedom.
    pub(crate) fn chi_square(counts: &[f64], n: usize, pdf: &dyn Fn(DVec3) -> f64) -> (f64, usize) {
        let sub = 16;
        let mut expected = vec![0.0; NT * NP + 1];
        for t in 0..NT {
            for p in 0..NP {
                let mut acc = 0.0;
                for a in 0..sub {
                    let z = (t as f64 + (a as f64 + 0.5) / sub as f64) / NT as f64;
                    let r = (1.0 - z * z).max(0.0).sqrt();
                    for b in 0..sub {
                        let phi = (p as f64 + (b as f64 + 0.5) / sub as f64) / NP as f64 * TAU;
                        acc += pdf(DVec3::new(r * phi.cos(), r * phi.sin(), z));
                    }
                }
                // Cell solid angle: (1 / NT) in cos theta times (2 pi / NP).
                expected[t * NP + p] = acc / (sub * sub) as f64 * (TAU / (NT * NP) as f64) * n as f64;
            }
        }
        let smooth: f64 = expected[..NT * NP].iter().sum();
        expected[NT * NP] = (n as f64 - smooth).max(0.0);
        let (mut chi2, mut dof, mut pool_e, mut pool_c) = (0.0, 0usize, 0.0, 0.0);
        for (c, e) in counts.iter().zip(&expected) {
            if *e < 5.0 {
                pool_e += e;
                pool_c += c;
            } else {
                chi2 += (c - e) * (c - e) / e;
                dof += 1;
            }
        }
        if pool_e >= 5.0 {
            chi2 += (pool_c - pool_e) * (pool_c - pool_e) / pool_e;
            dof += 1;
        } else {
            // Draws where (almost) none are expected: they must be (almost) none.
            assert!(pool_c <= 5.0 + 3.0 * pool_e.sqrt(), "{pool_c} draws where {pool_e} were expected");
        }
        (chi2, dof.saturating_sub(1).max(1))
    }

    fn shaders() -> Vec<Bsdf> {
        vec![
            Bsdf::lambert(DVec3::splat(0.8)),
            Bsdf::Phong { diffuse: DVec3::splat(0.6), specular: DVec3::splat(0.3), shininess: 40.0 },
            Bsdf::Phong { diffuse: DVec3::new(0.15, 0.3, 0.6), specular: DVec3::splat(0.4), shininess: 120.0 },
            Bsdf::Phong { diffuse: DVec3::ZERO, specular: DVec3::ONE, shininess: 8.0 },
            Bsdf::CarPaint {
                base: DVec3::new(0.7, 0.05, 0.05),
                flake: DVec3::splat(0.25),
                flake_shininess: 60.0,
                coat_ior: 1.5,
            },
            Bsdf::CarPaint { base: DVec3::splat(0.3), flake: DVec3::splat(0.6), flake_shininess: 20.0, coat_ior: 1.6 },
            Bsdf::Mirror { tint: DVec3::new(0.9, 0.8, 0.7) },
            Bsdf::Glass { ior: 1.5, tint: DVec3::ONE, thin: false },
            Bsdf::Glass { ior: 1.5, tint: DVec3::new(0.9, 0.95, 0.9), thin: true },
        ]
    }

    fn outgoing() -> Vec<DVec3> {
        [3.0f64, 30.0, 60.0, 80.0]
            .iter()
            .map(|d| DVec3::new(d.to_radians().sin(), 0.3 * d.to_radians().sin(), d.to_radians().cos()).normalize())
            .collect()
    }

    #[test]
    fn every_shader_draws_directions_with_the_density_it_reports() {
        // pbrt-v4's chi-square test of each BSDF's Sample_f against its PDF, over a theta x
        // phi grid, at the 99.9% level; the delta lobes' draws are one more cell.
        let n = 200_000;
        for (k, s) in shaders().iter().enumerate() {
            for (j, wo) in outgoing().into_iter().enumerate() {
                let mut counts = vec![0.0; NT * NP + 1];
                for i in 0..n as u64 {
                    let key = (k as u64) << 40 | (j as u64) << 32 | i;
                    let u = (unit(3 * key), unit(3 * key + 1));
                    match s.sample(DVec3::Z, wo, true, u, unit(3 * key + 2)) {
                        Some(x) if x.delta => counts[NT * NP] += 1.0,
                        Some(x) => counts[cell(x.wi).expect("a smooth draw above the surface")] += 1.0,
                        // A draw under the surface: a smooth one, in no cell (its density is
                        // what the grid's cells miss, counted with the delta cell).
                        None => counts[NT * NP] += 1.0,
                    }
                }
                let (chi2, dof) = chi_square(&counts, n, &|wi| s.pdf(DVec3::Z, wo, wi));
                assert!(chi2 < chi2_999(dof), "{s:?} from {wo}: chi-square {chi2:.1} over {dof} dof");
                // The control: the same draws against a slightly wrong density (the highlight
                // chosen 30% more often and 15% sharper, or a few percent of a cos^1 lobe in
                // Lambert's) are refused.
                if let Bsdf::Phong { diffuse, specular, shininess } = *s {
                    let wrong = if specular == DVec3::ZERO {
                        Bsdf::Phong { diffuse: diffuse * 1.05, specular: diffuse * 0.05, shininess: 1.0 }
                    } else {
                        Bsdf::Phong { diffuse, specular: specular * 1.3, shininess: shininess * 1.15 }
                    };
                    let (bad, dof) = chi_square(&counts, n, &|wi| wrong.pdf(DVec3::Z, wo, wi));
                    assert!(bad > chi2_999(dof), "{s:?} from {wo}: a wrong density passes ({bad:.1} over {dof} dof)");
                }
            }
        }
    }

    #[test]
    fn sampled_weights_average_to_the_evaluated_albedo() {
        // The estimator E[weight] against the shader's own evaluation (direct + specular),
        // within four standard errors; every smooth weight is direct / pdf exactly.
        let n = 200_000;
        for (k, s) in shaders().iter().enumerate() {
            for (j, wo) in outgoing().into_iter().enumerate() {
                let (mut sum, mut sq) = (DVec3::ZERO, DVec3::ZERO);
                for i in 0..n as u64 {
                    let key = 0x77 << 48 | (k as u64) << 40 | (j as u64) << 32 | i;
                    let u = (unit(3 * key), unit(3 * key + 1));
                    if let Some(x) = s.sample(DVec3::Z, wo, true, u, unit(3 * key + 2)) {
                        if !x.delta {
                            let want = s.direct(DVec3::Z, wo, x.wi) / s.pdf(DVec3::Z, wo, x.wi);
                            assert!((x.weight - want).length() <= 1e-12 * want.length().max(1.0));
                        }
                        sum += x.weight;
                        sq += x.weight * x.weight;
                    }
                }
                let mean = sum / n as f64;
                let se = ((sq / n as f64 - mean * mean).max(DVec3::ZERO) / n as f64).powf(0.5);
                let want = albedo(s, wo);
                let err = (mean - want).abs();
                assert!(
                    err.cmple(se * 4.0 + DVec3::splat(2e-3)).all(),
                    "{s:?} from {wo}: sampled {mean} vs evaluated {want} (se {se})"
                );
            }
        }
    }

    #[test]
    fn every_lobe_alone_conserves_energy() {
        // Each lobe at full strength, by the evaluation and by the sampled estimate: never
        // more out than in; the lossless dielectrics exactly all.
        let lobes = [
            ("Lambert", Bsdf::lambert(DVec3::ONE), None, 1.0),
            ("Blinn highlight", Bsdf::Phong { diffuse: DVec3::ZERO, specular: DVec3::ONE, shininess: 40.0 }, None, 1.0),
            (
                "coat",
                Bsdf::CarPaint { base: DVec3::ZERO, flake: DVec3::ZERO, flake_shininess: 30.0, coat_ior: 1.5 },
                None,
                1.0,
            ),
            (
                "base under the coat",
                Bsdf::CarPaint { base: DVec3::ONE, flake: DVec3::ZERO, flake_shininess: 30.0, coat_ior: 1.5 },
                None,
                1.0,
            ),
            (
                "flakes under the coat",
                Bsdf::CarPaint { base: DVec3::ZERO, flake: DVec3::ONE, flake_shininess: 30.0, coat_ior: 1.5 },
                None,
                1.0,
            ),
            (
                "bare flakes",
                Bsdf::CarPaint { base: DVec3::ZERO, flake: DVec3::ONE, flake_shininess: 30.0, coat_ior: 1.0 },
                None,
                1.0,
            ),
            (
                "bare broad flakes",
                Bsdf::CarPaint { base: DVec3::ZERO, flake: DVec3::ONE, flake_shininess: 2.0, coat_ior: 1.0 },
                None,
                1.0,
            ),
            ("mirror", Bsdf::Mirror { tint: DVec3::ONE }, Some(1.0), 1.0),
            ("solid glass", Bsdf::Glass { ior: 1.5, tint: DVec3::ONE, thin: false }, Some(1.0), 1.0),
            ("thin pane", Bsdf::Glass { ior: 1.5, tint: DVec3::ONE, thin: true }, Some(1.0), 1.0),
        ];
        let n = 50_000;
        for (name, s, exact, bound) in lobes {
            for k in 0..9 {
                let a = (k as f64 * 10.0 + 1.0).to_radians();
                let wo = DVec3::new(a.sin(), 0.0, a.cos());
                let e = albedo(&s, wo);
                assert!(e.max_element() <= bound + 2e-3, "{name} at {k}0 degrees reflects {e}");
                let mut sum = DVec3::ZERO;
                for i in 0..n as u64 {
                    let key = 0x99 << 48 | (k as u64) << 32 | i;
                    if let Some(x) = s.sample(DVec3::Z, wo, true, (unit(3 * key), unit(3 * key + 1)), unit(3 * key + 2))
                    {
                        sum += x.weight;
                    }
                }
                let mean = sum / n as f64;
                assert!(mean.max_element() <= bound + 0.02, "{name} at {k}0 degrees: sampled albedo {mean}");
                if let Some(x) = exact {
                    assert!((mean - DVec3::splat(x)).abs().max_element() < 1e-12, "{name}: {mean}");
                }
            }
        }
        // Solid glass seen from inside: reflection and refraction still sum to one.
        let s = Bsdf::Glass { ior: 1.5, tint: DVec3::ONE, thin: false };
        let wo = DVec3::new(0.3, 0.0, 0.95).normalize();
        for i in 0..1000u64 {
            let x = s.sample(DVec3::Z, wo, false, (unit(i), unit(i + 7)), unit(i + 13)).expect("a draw");
            assert_eq!(x.weight, DVec3::ONE);
        }
    }
}
