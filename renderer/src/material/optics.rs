//! Geometric optics at an interface: reflection, refraction by Snell's law, and the exact
//! unpolarised Fresnel reflectance of a dielectric (Born & Wolf, "Principles of Optics").

use glam::DVec3;

/// The mirror direction of `d` (pointing towards the surface) about unit normal `n`.
#[inline]
pub fn reflect(d: DVec3, n: DVec3) -> DVec3 {
    d - n * (2.0 * d.dot(n))
}

/// The refracted direction of unit `d` (towards the surface) through unit normal `n` (on the
/// side `d` comes from), with `eta = n_incident / n_transmitted`; `None` beyond the
/// critical angle (total internal reflection).
#[inline]
pub fn refract(d: DVec3, n: DVec3, eta: f64) -> Option<DVec3> {
    let cos_i = -d.dot(n);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((d * eta + n * (eta * cos_i - cos_t)).normalize())
}

/// Unpolarised Fresnel reflectance for incidence cosine `cos_i` (>= 0) going from index
/// `n_i` into `n_t`; 1 under total internal reflection.
pub fn fresnel_dielectric(cos_i: f64, n_i: f64, n_t: f64) -> f64 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let eta = n_i / n_t;
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (n_i * cos_i - n_t * cos_t) / (n_i * cos_i + n_t * cos_t);
    let rp = (n_t * cos_i - n_i * cos_t) / (n_t * cos_i + n_i * cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// Reflectance and transmittance of a thin parallel pane of index `ior` with one-way
/// transmittance `absorb` (per colour channel) along the refracted path, summing all inner
/// reflections: `R' = R + (1-R)^2 R A^2 / (1 - R^2 A^2)`, `T' = (1-R)^2 A / (1 - R^2 A^2)`.
/// Rays pass a thin pane undeflected, as CAD windows are single sheets.
pub fn thin_pane(cos_i: f64, ior: f64, absorb: DVec3) -> (DVec3, DVec3) {
    let r = fresnel_dielectric(cos_i, 1.0, ior);
    let a2 = absorb * absorb;
    let denom = DVec3::ONE - a2 * (r * r);
    let refl = DVec3::splat(r) + a2 * ((1.0 - r) * (1.0 - r) * r) / denom;
    let trans = absorb * ((1.0 - r) * (1.0 - r)) / denom;
    (refl, trans)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_incidence_reflectance_is_the_classic_formula() {
        for n in [1.33, 1.5, 2.4] {
            let r = fresnel_dielectric(1.0, 1.0, n);
            let want = ((n - 1.0) / (n + 1.0)).powi(2);
            assert!((r - want).abs() < 1e-12, "n = {n}: {r} vs {want}");
            assert!((fresnel_dielectric(1.0, n, 1.0) - want).abs() < 1e-12);
        }
    }

    #[test]
    fn refraction_obeys_snell_and_reflection_takes_over_past_the_critical_angle() {
        let n = DVec3::Z;
        for k in 1..90 {
            let a = (k as f64).to_radians();
            let d = DVec3::new(a.sin(), 0.0, -a.cos());
            // Into glass: sin t = sin i / 1.5.
            let t = refract(d, n, 1.0 / 1.5).expect("no TIR entering glass");
            assert!((t.x - a.sin() / 1.5).abs() < 1e-12 && t.z < 0.0);
            assert!(((reflect(d, n)) - DVec3::new(a.sin(), 0.0, a.cos())).length() < 1e-12);
            // Out of glass: beyond asin(1 / 1.5) everything reflects.
            let critical = (1.0f64 / 1.5).asin();
            let out = refract(d, n, 1.5);
            assert_eq!(out.is_none(), a > critical, "angle {k}");
            if let Some(o) = out {
                assert!((o.x - 1.5 * a.sin()).abs() < 1e-12);
            }
            assert_eq!(fresnel_dielectric(a.cos(), 1.5, 1.0) == 1.0, a > critical);
        }
    }

    #[test]
    fn reflectance_rises_to_one_at_grazing_angles() {
        let mut last = 0.0;
        for k in 0..=90 {
            let r = fresnel_dielectric((k as f64).to_radians().cos(), 1.0, 1.5);
            assert!(r >= last - 1e-12 && (0.0..=1.0).contains(&r));
            last = r;
        }
        assert!((last - 1.0).abs() < 1e-9);
    }

    #[test]
    fn a_thin_pane_never_creates_energy() {
        for k in 0..=90 {
            let c = (k as f64).to_radians().cos();
            for a in [1.0, 0.9, 0.5, 0.0] {
                let (r, t) = thin_pane(c, 1.5, DVec3::splat(a));
                let sum = r + t;
                assert!(sum.max_element() <= 1.0 + 1e-12, "cos {c}, absorb {a}: {sum}");
                if a == 1.0 {
                    assert!((sum - DVec3::ONE).length() < 1e-12, "lossless pane conserves energy");
                }
            }
        }
    }
}
