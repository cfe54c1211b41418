//! Surface scattering for the paper's shaders (section 3): Fresnel and refraction
//! ([`optics`]), car paint, glass, thin panes and mirrors ([`shaders`]). Pure functions of
//! directions in world space, so the integrator, the tests and the workbench share them.

pub mod btf;
pub mod optics;
pub mod shaders;
