//! The BTF at a hit point: texture coordinates from the patch `(u, v)` (or, on triangles, a
//! planar projection of the hit point), scaled and rotated, and the tangent frame the
//! directions are expressed in. [`BtfPoint::direct`] has the meaning of
//! [`crate::material::bsdf::Bsdf::direct`]: BRDF times cosine, for light from `wi`.

use glam::{DVec2, DVec3};

use super::compressed::Btf;
use super::interpolate::{Role, Scheme, Taps, taps_dir};

/// How a BTF is laid on a surface: `scale` tiles per unit of `(u, v)` (a patch's, or a
/// mesh's texture coordinates; on triangles without them, per unit of world length), the
/// texture turned by `rotation` radians, and the interpolation scheme.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BtfMapping {
    pub scale: f64,
    pub rotation: f64,
    pub scheme: Scheme,
}

/// Texture coordinates and texture-aligned tangent at a surface point: from `(u, v)` and
/// `dP/du` on a patch.
pub fn patch_mapping(m: &BtfMapping, u: f64, v: f64, dpdu: DVec3, n: DVec3) -> (f64, f64, DVec3) {
    let (sr, cr) = m.rotation.sin_cos();
    let tu = (dpdu - n * n.dot(dpdu)).normalize_or(crate::math::orthonormal_basis(n).0);
    let tv = n.cross(tu);
    let s = m.scale * (u * cr + v * sr);
    let t = m.scale * (v * cr - u * sr);
    (s, t, tu * cr + tv * sr)
}

/// On a triangle with texture coordinates (a mesh's `vt`): the coordinates at barycentric
/// `(b1, b2)` and the tangent `dP/du` of the triangle's linear map from texture to space;
/// `None` when the coordinates are degenerate (the triangle's uv area is zero).
pub fn triangle_mapping(
    m: &BtfMapping,
    v: &[DVec3; 3],
    uv: &[DVec2; 3],
    (b1, b2): (f64, f64),
    n: DVec3,
) -> Option<(f64, f64, DVec3)> {
    let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
    let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
    let det = d1.perp_dot(d2);
    if !det.is_finite() || det.abs() <= 1e-12 * d1.length_squared().max(d2.length_squared()) {
        return None;
    }
    let dpdu = (e1 * d2.y - e2 * d1.y) / det;
    let p = uv[0] * (1.0 - b1 - b2) + uv[1] * b1 + uv[2] * b2;
    Some(patch_mapping(m, p.x, p.y, dpdu, n))
}

/// On a triangle without texture coordinates: the hit point projected along the normal's
/// dominant axis, in world units.
pub fn planar_mapping(m: &BtfMapping, p: DVec3, n: DVec3) -> (f64, f64, DVec3) {
    let a = n.abs();
    let (x, y) = if a.x >= a.y && a.x >= a.z {
        (DVec3::Y, DVec3::Z)
    } else if a.y >= a.z {
        (DVec3::Z, DVec3::X)
    } else {
        (DVec3::X, DVec3::Y)
    };
    patch_mapping(m, p.dot(x), p.dot(y), x, n)
}

/// A BTF ready to be lit at one point seen from one direction: the texel (chosen by
/// stochastic bilinear filtering) and the outgoing taps, which all lights of the hit share.
pub struct BtfPoint<'a> {
    btf: &'a Btf,
    texel: usize,
    outgoing: Taps,
    tangent: DVec3,
    bitangent: DVec3,
    normal: DVec3,
    scheme: Scheme,
}

impl<'a> BtfPoint<'a> {
    /// `n` is the shading normal on the viewer's side, `wo` the unit direction to the viewer,
    /// `u` in `[0, 1)` picks the texel among the four around `(s, t)`.
    pub fn new(btf: &'a Btf, scheme: Scheme, (s, t, tangent): (f64, f64, DVec3), n: DVec3, wo: DVec3, u: f64) -> Self {
        let tangent = (tangent - n * n.dot(tangent)).normalize_or(crate::math::orthonormal_basis(n).0);
        let bitangent = n.cross(tangent);
        let local = DVec3::new(wo.dot(tangent), wo.dot(bitangent), wo.dot(n));
        let (texel, outgoing) = (btf.texel_stochastic(s, t, u), taps_dir(scheme, local, Role::Outgoing));
        Self { btf, texel, outgoing, tangent, bitangent, normal: n, scheme }
    }

    /// The BTF value (reflectance-factor units) for light from world direction `wi`.
    #[inline]
    pub fn value(&self, wi: DVec3) -> DVec3 {
        let local = DVec3::new(wi.dot(self.tangent), wi.dot(self.bitangent), wi.dot(self.normal));
        if local.z <= 0.0 {
            return DVec3::ZERO;
        }
        self.btf.lookup(self.texel, &taps_dir(self.scheme, local, Role::Incident), &self.outgoing)
    }

    /// BRDF times cosine (the value over pi), clamped at zero: PCA can ring below it.
    #[inline]
    pub fn direct(&self, _n: DVec3, _wo: DVec3, wi: DVec3) -> DVec3 {
        (self.value(wi) / std::f64::consts::PI).max(DVec3::ZERO)
    }

    /// The path tracer's proposal for light directions at this point: cosine-weighted about
    /// the normal (the BTF's value already holds its cosine, a measured material's largest
    /// common factor), with the weight `direct / pdf` evaluated through the BTF itself.
    /// Returns `(wi, weight, pdf)`; `None` where the BTF reflects nothing that way.
    #[inline]
    pub fn sample(&self, u: (f64, f64)) -> Option<(DVec3, DVec3, f64)> {
        let wi = crate::material::scatter::cosine_hemisphere(self.normal, u);
        let pdf = self.pdf(wi);
        if !(pdf > 0.0) {
            return None;
        }
        let f = self.direct(self.normal, wi, wi);
        (f != DVec3::ZERO).then_some((wi, f / pdf, pdf))
    }

    /// The density per unit solid angle of [`BtfPoint::sample`]'s directions: exactly what
    /// multiple importance sampling weighs light samples against.
    #[inline]
    pub fn pdf(&self, wi: DVec3) -> f64 {
        crate::material::scatter::cosine_pdf(self.normal, wi)
    }
}

#[cfg(test)]
mod tests {
    use super::super::compress::{CompressSettings, compress};
    use super::super::measure::RawBtf;
    use super::super::microgeometry::{MaterialKind, MicroGeometry};
    use super::*;

    #[test]
    fn a_triangle_with_texture_coordinates_maps_them_with_their_tangent() {
        let m = BtfMapping { scale: 2.0, rotation: 0.0, scheme: Scheme::Quadrilinear };
        // A right triangle in the plane z = 1, texture u along -y, v along +x, 3 units per tile.
        let v = [DVec3::new(0.0, 0.0, 1.0), DVec3::new(0.0, -3.0, 1.0), DVec3::new(3.0, 0.0, 1.0)];
        let uv = [DVec2::new(0.5, 0.25), DVec2::new(1.5, 0.25), DVec2::new(0.5, 1.25)];
        let (s, t, tangent) = triangle_mapping(&m, &v, &uv, (0.25, 0.5), DVec3::Z).expect("a mapping");
        // uv at the point: uv0 + 0.25 (1, 0) + 0.5 (0, 1).
        assert!((s - 2.0 * 0.75).abs() < 1e-12 && (t - 2.0 * 0.75).abs() < 1e-12, "{s} {t}");
        assert!((tangent - DVec3::new(0.0, -1.0, 0.0)).length() < 1e-12, "{tangent}");
        // Degenerate coordinates: no mapping (the planar one stands in).
        let flat = [DVec2::ZERO, DVec2::new(1.0, 1.0), DVec2::new(2.0, 2.0)];
        assert!(triangle_mapping(&m, &v, &flat, (0.2, 0.2), DVec3::Z).is_none());
    }

    #[test]
    fn a_flat_lambertian_btf_shades_as_lambert_in_any_frame() {
        let raw = RawBtf::measure(&MicroGeometry::new(MaterialKind::Flat, 2, 2));
        let btf = compress(&raw, &CompressSettings { clusters: 1, components: 2, iterations: 1, reassign: 1 }, None);
        let m = BtfMapping { scale: 3.0, rotation: 0.7, scheme: Scheme::Quadrilinear };
        let n = DVec3::new(0.3, 0.5, 0.8).normalize();
        let frame = patch_mapping(&m, 0.25, 0.6, DVec3::new(1.0, 0.2, -0.1), n);
        let wo = DVec3::new(-0.2, 0.1, 0.9).normalize();
        let p = BtfPoint::new(&btf, m.scheme, frame, n, wo, 0.5);
        for wi in [n, DVec3::new(0.9, 0.1, 0.4).normalize(), DVec3::new(-0.3, 0.8, 0.3).normalize()] {
            let cos = n.dot(wi).max(0.0);
            // Quadrilinear in theta is exact for cos theta only at the rings: within 1.5 %.
            let want = MaterialKind::FLAT_ALBEDO * cos / std::f64::consts::PI;
            let got = p.direct(n, wo, wi);
            assert!((got - want).abs().max_element() < 0.015 * want.max_element() + 1e-6, "{wi}: {got} vs {want}");
        }
        assert_eq!(p.direct(n, wo, -n), DVec3::ZERO);
    }

    #[test]
    fn the_btf_proposal_draws_with_its_density_and_estimates_the_btf_albedo() {
        use crate::material::scatter::tests::{NP, NT, cell, chi_square, chi2_999, unit};
        // Chi-square of the cosine proposal against the density the integrator uses, and the
        // mean weight against the BTF's albedo by quadrature (its evaluation alone).
        let raw = RawBtf::measure(&MicroGeometry::new(MaterialKind::Leather, 2, 2));
        let btf = compress(&raw, &CompressSettings { clusters: 1, components: 4, iterations: 2, reassign: 1 }, None);
        let frame = (0.3, 0.6, DVec3::X);
        for wo in [DVec3::new(0.2, 0.1, 0.97).normalize(), DVec3::new(0.8, -0.3, 0.5).normalize()] {
            let p = BtfPoint::new(&btf, Scheme::Quadrilinear, frame, DVec3::Z, wo, 0.4);
            let n = 200_000;
            let mut counts = vec![0.0; NT * NP + 1];
            let (mut sum, mut sq) = (DVec3::ZERO, DVec3::ZERO);
            for i in 0..n as u64 {
                let u = (unit(2 * i + 0xb7f), unit(2 * i + 0xb80));
                let wi = crate::material::scatter::cosine_hemisphere(DVec3::Z, u);
                counts[cell(wi).unwrap_or(NT * NP)] += 1.0;
                if let Some((wi, w, pdf)) = p.sample(u) {
                    assert!((pdf - p.pdf(wi)).abs() < 1e-15 && (w - p.direct(DVec3::Z, wo, wi) / pdf).length() < 1e-12);
                    sum += w;
                    sq += w * w;
                }
            }
            let (chi2, dof) = chi_square(&counts, n, &|wi| p.pdf(wi));
            assert!(chi2 < chi2_999(dof), "chi-square {chi2:.1} over {dof} dof");
            let (nt, np) = (200, 200);
            let mut albedo = DVec3::ZERO;
            for a in 0..nt {
                let c = (a as f64 + 0.5) / nt as f64;
                let r = (1.0 - c * c).sqrt();
                for b in 0..np {
                    let phi = (b as f64 + 0.5) / np as f64 * std::f64::consts::TAU;
                    albedo += p.direct(DVec3::Z, wo, DVec3::new(r * phi.cos(), r * phi.sin(), c));
                }
            }
            albedo *= std::f64::consts::TAU / (nt * np) as f64;
            let mean = sum / n as f64;
            let se = ((sq / n as f64 - mean * mean).max(DVec3::ZERO) / n as f64).powf(0.5);
            assert!((mean - albedo).abs().cmple(se * 4.0 + DVec3::splat(2e-3)).all(), "{mean} vs {albedo}");
        }
    }
}
