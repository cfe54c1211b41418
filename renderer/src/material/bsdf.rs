//! Every material's scattering function, in one convention: Phong, and the paper's shaders
//! (section 3): car paint as a Fresnel-weighted clear coat over a diffuse base with a glossy
//! metallic-flake lobe, solid and thin glass, mirrors; measured BTFs are named here and
//! evaluated by the integrator. `direct` is the BRDF times the cosine for light samples;
//! `specular` lists the perfectly specular continuations that recursive ray tracing follows.

use glam::DVec3;

use crate::material::btf::surface::BtfMapping;
use crate::material::optics::{fresnel_dielectric, reflect, refract, thin_pane};

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Bsdf {
    /// Lambert plus the Blinn-Phong lobe `specular (n . h)^shininess / pi`: `specular` is the
    /// highlight's peak under a light facing the surface, as the MTL format's `Ks`; the lobe's
    /// albedo is at most `specular`.
    Phong { diffuse: DVec3, specular: DVec3, shininess: f64 },
    /// Clear coat of index `coat_ior` (mirror reflection by Fresnel) over a diffuse `base`
    /// and a glossy `flake` lobe; what the coat reflects the base does not receive.
    CarPaint { base: DVec3, flake: DVec3, flake_shininess: f64, coat_ior: f64 },
    /// A dielectric of index `ior`. Solid glass attenuates by `tint` per unit length inside
    /// (Beer-Lambert, applied by the integrator); a thin pane multiplies `tint` once and
    /// passes rays undeflected.
    Glass { ior: f64, tint: DVec3, thin: bool },
    /// A perfect mirror of reflectance `tint`.
    Mirror { tint: DVec3 },
    /// A measured-like material: BTF `btf` of the scene's `btfs`, laid on by `mapping`. Its
    /// reflection depends on the hit point's texture coordinates and frame, so the integrator
    /// evaluates it through [`crate::material::btf::surface::Reflector`]; here it reflects
    /// nothing.
    Btf { btf: u32, mapping: BtfMapping },
    /// A shadow catcher (Debevec 1998, "Rendering synthetic objects into real scenes": the
    /// local scene seen only through the light it loses): it shows what lies behind it (the
    /// environment, or the background), darkened by the fraction of the light the scene's
    /// objects hide from it, weighted by `shadow` (1: the full shadow), plus the objects'
    /// mirror reflection weighted by `reflection` times Fresnel's (0: none). Where nothing
    /// shadows or is reflected it is the backdrop exactly, so its edge never shows. The
    /// integrator shades it (see `shade`); here it reflects nothing.
    ShadowCatcher { shadow: f64, reflection: f64 },
}

/// A specular continuation: direction and the throughput weight it carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Continuation {
    pub dir: DVec3,
    pub weight: DVec3,
    /// True where the ray enters or leaves a solid medium (for absorption).
    pub transmits: bool,
}

/// The Blinn-Phong lobe `(n . h)^s / pi` times `n . wi` (Blinn 1977), its peak `1 / pi`
/// whatever `s`.
fn blinn(n: DVec3, wo: DVec3, wi: DVec3, s: f64) -> f64 {
    let h = (wo + wi).normalize_or_zero();
    n.dot(h).max(0.0).powf(s) / std::f64::consts::PI * n.dot(wi).max(0.0)
}

/// The same lobe scaled so that it reflects all it receives seen head-on, and less towards the
/// horizon, which cuts it (the exact factor `(s + 2)(s + 4) / (8 (2^(-s/2) + s))`, Giesen 2009,
/// "On the Blinn-Phong normalization factor"; Real-Time Rendering's `(s + 8) / 8` approximates
/// it and reflected up to 1.09): car paint's metallic flakes.
fn normalized_blinn(n: DVec3, wo: DVec3, wi: DVec3, s: f64) -> f64 {
    (s + 2.0) * (s + 4.0) / (8.0 * ((-0.5 * s).exp2() + s)) * blinn(n, wo, wi, s)
}

/// A material that names no kind: grey Phong.
pub const DEFAULT_PHONG: (DVec3, DVec3, f64) = (DVec3::splat(0.7), DVec3::splat(0.2), 40.0);

impl Default for Bsdf {
    fn default() -> Self {
        let (diffuse, specular, shininess) = DEFAULT_PHONG;
        Bsdf::Phong { diffuse, specular, shininess }
    }
}

impl Bsdf {
    /// Lambert: Phong without a highlight.
    pub fn lambert(diffuse: DVec3) -> Bsdf {
        Bsdf::Phong { diffuse, specular: DVec3::ZERO, shininess: DEFAULT_PHONG.2 }
    }

    /// The diffuse reflectance a texture scales and ambient light lights: Phong's `diffuse`,
    /// car paint's `base`; zero for the others.
    pub fn diffuse(&self) -> DVec3 {
        match *self {
            Bsdf::Phong { diffuse, .. } => diffuse,
            Bsdf::CarPaint { base, .. } => base,
            Bsdf::Glass { .. } | Bsdf::Mirror { .. } | Bsdf::Btf { .. } | Bsdf::ShadowCatcher { .. } => DVec3::ZERO,
        }
    }

    /// The diffuse lobe alone and the rest: `direct` is their sum.
    pub fn split_diffuse(&self) -> (Bsdf, Bsdf) {
        let d = match *self {
            Bsdf::Phong { diffuse, shininess, .. } => Bsdf::Phong { diffuse, specular: DVec3::ZERO, shininess },
            Bsdf::CarPaint { base, flake_shininess, coat_ior, .. } => {
                Bsdf::CarPaint { base, flake: DVec3::ZERO, flake_shininess, coat_ior }
            }
            other => return (Bsdf::Mirror { tint: DVec3::ZERO }, other),
        };
        (d, self.map_diffuse(|_| DVec3::ZERO))
    }

    /// The reflectance the scene's ambient light lights: Phong's diffuse (the paper's
    /// shaders and BTFs take their light from the lights and the environment alone).
    pub fn ambient(&self) -> DVec3 {
        match *self {
            Bsdf::Phong { diffuse, .. } => diffuse,
            _ => DVec3::ZERO,
        }
    }

    /// True where [`Bsdf::diffuse`] is a parameter (so a texture can scale it).
    pub fn has_diffuse(&self) -> bool {
        matches!(self, Bsdf::Phong { .. } | Bsdf::CarPaint { .. })
    }

    /// This scattering function with its diffuse reflectance replaced by `f(diffuse)`.
    pub fn map_diffuse(&self, f: impl FnOnce(DVec3) -> DVec3) -> Bsdf {
        let mut b = *self;
        match &mut b {
            Bsdf::Phong { diffuse, .. } => *diffuse = f(*diffuse),
            Bsdf::CarPaint { base, .. } => *base = f(*base),
            Bsdf::Glass { .. } | Bsdf::Mirror { .. } | Bsdf::Btf { .. } | Bsdf::ShadowCatcher { .. } => {}
        }
        b
    }

    /// `f(wo, wi) (n . wi)` for light from `wi`, with `wo` towards the viewer and `n` the
    /// normal on the viewer's side; specular lobes are excluded (see [`Bsdf::specular`]).
    pub fn direct(&self, n: DVec3, wo: DVec3, wi: DVec3) -> DVec3 {
        let cos_i = n.dot(wi);
        if cos_i <= 0.0 || n.dot(wo) <= 0.0 {
            return DVec3::ZERO;
        }
        match *self {
            Bsdf::Phong { diffuse, specular, shininess } => {
                diffuse * (cos_i / std::f64::consts::PI) + specular * blinn(n, wo, wi, shininess)
            }
            Bsdf::CarPaint { base, flake, flake_shininess, coat_ior } => {
                // Light crosses the coat twice: in along wi, out along wo.
                let t = (1.0 - fresnel_dielectric(cos_i, 1.0, coat_ior))
                    * (1.0 - fresnel_dielectric(n.dot(wo), 1.0, coat_ior));
                (base * (cos_i / std::f64::consts::PI) + flake * normalized_blinn(n, wo, wi, flake_shininess)) * t
            }
            Bsdf::Glass { .. } | Bsdf::Mirror { .. } | Bsdf::Btf { .. } | Bsdf::ShadowCatcher { .. } => DVec3::ZERO,
        }
    }

    /// The specular continuations for a ray arriving along `d` (unit, towards the surface)
    /// at a surface with unit normal `n` (either side).
    pub fn specular(&self, d: DVec3, n: DVec3) -> Vec<Continuation> {
        let (n, entering) = if d.dot(n) < 0.0 { (n, true) } else { (-n, false) };
        let cos_i = -d.dot(n);
        let r = reflect(d, n);
        match *self {
            Bsdf::Phong { .. } | Bsdf::Btf { .. } | Bsdf::ShadowCatcher { .. } => Vec::new(),
            Bsdf::CarPaint { coat_ior, .. } => {
                let f = fresnel_dielectric(cos_i, 1.0, coat_ior);
                vec![Continuation { dir: r, weight: DVec3::splat(f), transmits: false }]
            }
            Bsdf::Mirror { tint } => vec![Continuation { dir: r, weight: tint, transmits: false }],
            Bsdf::Glass { ior, tint, thin: true } => {
                let (refl, trans) = thin_pane(cos_i, ior, tint);
                vec![
                    Continuation { dir: r, weight: refl, transmits: false },
                    Continuation { dir: d, weight: trans, transmits: false },
                ]
            }
            Bsdf::Glass { ior, thin: false, .. } => {
                let (n_i, n_t) = if entering { (1.0, ior) } else { (ior, 1.0) };
                let f = fresnel_dielectric(cos_i, n_i, n_t);
                let mut out = vec![Continuation { dir: r, weight: DVec3::splat(f), transmits: false }];
                if let Some(t) = refract(d, n, n_i / n_t) {
                    out.push(Continuation { dir: t, weight: DVec3::splat(1.0 - f), transmits: true });
                }
                out
            }
        }
    }
}

/// Beer-Lambert transmittance over `distance` inside a medium that transmits `tint` per
/// unit length.
pub fn absorption(tint: DVec3, distance: f64) -> DVec3 {
    DVec3::new(tint.x.max(1e-12).powf(distance), tint.y.max(1e-12).powf(distance), tint.z.max(1e-12).powf(distance))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// `integral of direct(wo, wi) over the hemisphere` by a fine midpoint rule in
    /// (cos theta, phi), plus the specular weights: the albedo seen from `wo`.
    pub(crate) fn albedo(s: &Bsdf, wo: DVec3) -> DVec3 {
        let n = DVec3::Z;
        let (nt, np) = (400, 400);
        let mut sum = DVec3::ZERO;
        for a in 0..nt {
            let c = (a as f64 + 0.5) / nt as f64;
            let r = (1.0 - c * c).sqrt();
            for b in 0..np {
                let phi = (b as f64 + 0.5) / np as f64 * std::f64::consts::TAU;
                let wi = DVec3::new(r * phi.cos(), r * phi.sin(), c);
                sum += s.direct(n, wo, wi);
            }
        }
        let direct = sum * (std::f64::consts::TAU / (nt * np) as f64);
        direct + s.specular(-wo, n).iter().map(|c| c.weight).sum::<DVec3>()
    }

    fn shaders() -> Vec<Bsdf> {
        vec![
            Bsdf::Phong { diffuse: DVec3::splat(0.6), specular: DVec3::splat(0.3), shininess: 40.0 },
            Bsdf::CarPaint {
                base: DVec3::new(0.7, 0.05, 0.05),
                flake: DVec3::splat(0.25),
                flake_shininess: 60.0,
                coat_ior: 1.5,
            },
            Bsdf::CarPaint { base: DVec3::ONE, flake: DVec3::ZERO, flake_shininess: 1.0, coat_ior: 1.5 },
            Bsdf::Glass { ior: 1.5, tint: DVec3::ONE, thin: false },
            Bsdf::Glass { ior: 1.5, tint: DVec3::new(0.9, 0.95, 0.9), thin: true },
            Bsdf::Mirror { tint: DVec3::splat(0.9) },
        ]
    }

    #[test]
    fn energy_never_grows() {
        for s in shaders() {
            for k in 0..9 {
                let a = (k as f64 * 10.0 + 1.0).to_radians();
                let wo = DVec3::new(a.sin(), 0.0, a.cos());
                let e = albedo(&s, wo);
                assert!(e.max_element() <= 1.0 + 2e-3, "{s:?} at {k}0 degrees reflects {e}");
            }
        }
    }

    #[test]
    fn white_lambert_under_a_white_sky_shows_its_albedo() {
        // The furnace test at the shader level: L = 1 everywhere gives radiance = albedo.
        let s = Bsdf::Phong { diffuse: DVec3::ONE, specular: DVec3::ZERO, shininess: 1.0 };
        let e = albedo(&s, DVec3::new(0.3, 0.2, 0.9).normalize());
        assert!((e - DVec3::ONE).length() < 1e-4, "{e}");
    }

    #[test]
    fn a_phong_highlight_peaks_at_its_specular_whatever_the_shininess() {
        // Under a unit light (the lights' convention multiplies by pi) facing the surface and
        // the viewer: diffuse + specular, as in the MTL format and a light-lit scene file.
        for shininess in [0.0, 1.0, 40.0, 800.0] {
            let s = Bsdf::Phong { diffuse: DVec3::splat(0.5), specular: DVec3::splat(0.25), shininess };
            let peak = s.direct(DVec3::Z, DVec3::Z, DVec3::Z) * std::f64::consts::PI;
            assert!((peak - DVec3::splat(0.75)).length() < 1e-12, "{shininess}: {peak}");
        }
        // With shininess 0 the lobe is Lambert's: albedo `specular` exactly.
        let flat = Bsdf::Phong { diffuse: DVec3::ZERO, specular: DVec3::ONE, shininess: 0.0 };
        assert!((albedo(&flat, DVec3::new(0.3, 0.2, 0.9).normalize()) - DVec3::ONE).length() < 1e-4);
    }

    #[test]
    fn car_paint_reflects_more_at_grazing_angles() {
        let s = Bsdf::CarPaint { base: DVec3::splat(0.5), flake: DVec3::ZERO, flake_shininess: 1.0, coat_ior: 1.5 };
        let coat = |deg: f64| {
            s.specular(-DVec3::new(deg.to_radians().sin(), 0.0, deg.to_radians().cos()), DVec3::Z)[0].weight.x
        };
        assert!((coat(0.0) - 0.04).abs() < 1e-9);
        assert!(coat(60.0) > coat(0.0) && coat(85.0) > 0.4);
    }

    #[test]
    fn solid_glass_splits_by_fresnel_and_reflects_totally_inside() {
        let s = Bsdf::Glass { ior: 1.5, tint: DVec3::ONE, thin: false };
        let d = DVec3::new(0.6, 0.0, -0.8);
        let c = s.specular(d, DVec3::Z);
        assert_eq!(c.len(), 2);
        assert!(((c[0].weight + c[1].weight) - DVec3::ONE).length() < 1e-12 && c[1].transmits);
        // Inside, beyond the critical angle (41.8 degrees), only reflection remains.
        let inside = DVec3::new(0.8, 0.0, 0.6); // leaving through the top at 53 degrees
        let c = s.specular(inside, DVec3::Z);
        assert_eq!(c.len(), 1);
        assert!((c[0].weight - DVec3::ONE).length() < 1e-12);
    }

    #[test]
    fn absorption_follows_beer_lambert() {
        let t = DVec3::new(0.5, 0.9, 1.0);
        assert!((absorption(t, 2.0) - DVec3::new(0.25, 0.81, 1.0)).length() < 1e-12);
        assert_eq!(absorption(t, 0.0), DVec3::ONE);
    }
}
