//! Surface scattering for the paper's shaders (section 3): Fresnel and refraction
//! ([`optics`]), car paint, glass, thin panes and mirrors ([`bsdf`]), and the importance
//! sampling of each ([`scatter`]) that the path-traced integrator draws directions with.
//! Pure functions of directions in world space, so the integrators, the tests and the
//! workbench share them.

pub mod bsdf;
pub mod btf;
pub mod optics;
pub mod scatter;
pub mod texture;

use glam::DVec3;

/// What light samples are weighted with at a hit: `f(wo, wi) (n . wi)`.
pub trait Reflect {
    fn direct(&self, n: DVec3, wo: DVec3, wi: DVec3) -> DVec3;
}

impl Reflect for bsdf::Bsdf {
    #[inline]
    fn direct(&self, n: DVec3, wo: DVec3, wi: DVec3) -> DVec3 {
        bsdf::Bsdf::direct(self, n, wo, wi)
    }
}
