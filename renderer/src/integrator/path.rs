//! Unidirectional path tracing (Kajiya 1986) with next-event estimation, after pbrt-v4's
//! `PathIntegrator`: at every vertex with a smooth lobe, one shadow ray to each point and
//! directional light and one environment sample drawn from the map's importance distribution;
//! then the shader's own sample ([`crate::material::scatter`]) continues the path. Light that
//! two strategies can find (the environment: by its light sample and by a BSDF sample that
//! escapes) is weighted by the power heuristic with exponent 2 (Veach & Guibas 1995; Veach
//! 1997, ch. 9); delta lights and delta lobes have one strategy and weight one. Russian
//! roulette (Arvo & Kirk 1990) ends paths by their throughput after the second bounce.
//!
//! Conventions shared with the direct mode ([`crate::shade`]): the lights' intensity unit
//! (a white Lambertian facing a unit light is 1), two-sided shading, Beer-Lambert
//! absorption inside solid glass, refraction without the `eta^2` radiance scaling (the
//! camera paths that enter a solid also leave it, where the factors cancel). The scene's
//! `ambient` term, the direct mode's stand-in for indirect light, is left out: here the
//! indirect light is traced.

use std::f64::consts::PI;

use glam::DVec3;

use super::sampler::PathSampler;
use crate::material::Reflect;
use crate::material::bsdf::{Bsdf, absorption};
use crate::material::scatter::ScatterSample;
use crate::math::Ray;
use crate::scene::{Environment, Light, Scene, Shading};
use crate::shade::{Reflector, light_rays};
use crate::trace_scene::TraceScene;

/// Paths end after this many surfaces whatever their throughput; Russian roulette ends
/// nearly all long before (a closed room of albedo 0.8 reaches it with probability 1e-6).
pub const MAX_BOUNCES: u32 = 64;
/// Russian roulette starts at this depth (pbrt-v4: `depth > 1`).
const ROULETTE_DEPTH: u32 = 2;

/// The power heuristic, exponent 2 (Veach 1997, eq. 9.13), for one sample of strategy
/// `a` against one of strategy `b`.
#[inline]
pub fn power_heuristic(a: f64, b: f64) -> f64 {
    let (a2, b2) = (a * a, b * b);
    if a2.is_infinite() {
        return 1.0;
    }
    if a2 + b2 > 0.0 { a2 / (a2 + b2) } else { 0.0 }
}

impl Reflector<'_> {
    /// The shader's or the BTF's own direction sample (see [`Bsdf::sample`]).
    #[inline]
    fn sample(&self, n: DVec3, wo: DVec3, front: bool, u: (f64, f64), u_lobe: f64) -> Option<ScatterSample> {
        match self {
            Reflector::Bsdf(b) => b.sample(n, wo, front, u, u_lobe),
            Reflector::Btf(p) => {
                p.sample(u).map(|(wi, weight, pdf)| ScatterSample { wi, weight, pdf, delta: false, transmits: false })
            }
        }
    }

    /// The density of [`Reflector::sample`]'s smooth draws at `wi`.
    #[inline]
    fn pdf(&self, n: DVec3, wo: DVec3, wi: DVec3) -> f64 {
        match self {
            Reflector::Bsdf(b) => b.pdf(n, wo, wi),
            Reflector::Btf(p) => p.pdf(wi),
        }
    }

    /// Whether light samples can reach it (some lobe is smooth).
    #[inline]
    fn smooth(&self) -> bool {
        match self {
            Reflector::Bsdf(b) => !b.is_delta(),
            Reflector::Btf(_) => true,
        }
    }
}

/// Radiance arriving along `ray` (a camera ray), estimated by one path drawn with `sampler`.
/// Under a surface analysis ([`crate::analysis`]) the colour the analysis gives the camera
/// ray's first hit, as the direct mode shows it: an analysis is never lit.
pub fn radiance(ts: &TraceScene, scene: &Scene, lights: &[Light], ray: &Ray, sampler: &mut PathSampler) -> DVec3 {
    let shading = &scene.shading;
    if let Some(a) = &shading.analysis {
        return crate::analysis::shade(a, ts, scene, ray, ts.intersect(ray).as_ref());
    }
    let env = shading.environment.as_ref();
    let (mut l, mut beta, mut ray) = (DVec3::ZERO, DVec3::ONE, *ray);
    // The density of the smooth BSDF sample that made `ray`: `None` for the camera ray and
    // after a delta lobe, which no light sample could have found.
    let mut bsdf_pdf: Option<f64> = None;
    // The per-unit-length transmittance of the solid glass the path travels in.
    let mut medium: Option<DVec3> = None;
    for depth in 0..MAX_BOUNCES {
        let Some(hit) = ts.intersect(&ray) else {
            l += beta * escaped(shading, env, ray.dir, depth, bsdf_pdf);
            break;
        };
        if let Some(tint) = medium {
            beta *= absorption(tint, hit.t * ray.dir.length());
        }
        let s = ts.surface(&hit);
        let mi = shading.material_index(s.material) as usize;
        if let Some(e) = shading.emission.get(mi) {
            // Emitting surfaces have no light-sampling strategy: BSDF sampling alone finds them.
            l += beta * *e;
        }
        let m = &shading.materials[mi];
        if let Bsdf::ShadowCatcher { .. } = m.bsdf {
            // A shadow catcher is defined against its backdrop by the direct mode's light
            // samples (Debevec 1998's differential rendering): that shading ends the path.
            l += beta * crate::shade::radiance(ts, scene, lights, &ray, sampler.seed());
            break;
        }
        let view = -ray.dir.normalize();
        let front = s.normal.dot(view) >= 0.0;
        let n = if front { s.normal } else { -s.normal };
        let ng = if s.geometric_normal.dot(view) < 0.0 { -s.geometric_normal } else { s.geometric_normal };
        let texel = m.texture.as_ref().map(|t| t.sample(s.uv));
        let bsdf = texel.map_or(m.bsdf, |t| m.bsdf.map_diffuse(|d| d * t));
        let u = sampler.vertex();
        let surf = Reflector::at(scene, ts, &hit, &bsdf, (n, view), sampler.seed());
        if surf.smooth() {
            let visible = |wi: DVec3, dist: f64| !ts.occluded_departing(&ts.leave(&hit, ng, wi, dist * (1.0 - 1e-9)));
            // Next-event estimation: the delta lights, each by its shadow ray...
            for (wi, dist, e) in light_rays(lights, hit.point) {
                let f = surf.direct(n, view, wi);
                if f != DVec3::ZERO && visible(wi, dist) {
                    l += beta * e * f * PI;
                }
            }
            // ... and the environment by one sample of its distribution, MIS-weighted
            // against the BSDF's density for the same direction.
            if let Some(env) = env
                && let Some((wi, pdf_light)) = env.distribution.sample_dir(&env.map, u.light)
            {
                let f = surf.direct(n, view, wi);
                if f != DVec3::ZERO && visible(wi, f64::INFINITY) {
                    let w = power_heuristic(pdf_light, surf.pdf(n, view, wi));
                    l += beta * f * env.map.radiance(wi).as_dvec3() * (w / pdf_light);
                }
            }
        }
        let Some(bs) = surf.sample(n, view, front, u.direction, u.choice.0) else { break };
        beta *= bs.weight;
        if !(beta.max_element() > 0.0) || !beta.is_finite() {
            break;
        }
        bsdf_pdf = (!bs.delta).then_some(bs.pdf);
        if let (true, Bsdf::Glass { tint, thin: false, .. }) = (bs.transmits, bsdf) {
            // Refracted in through the outward side: inside the solid until it leaves.
            medium = front.then_some(tint);
        }
        let side = if bs.wi.dot(ng) >= 0.0 { ng } else { -ng };
        ray = ts.leave(&hit, side, bs.wi, f64::INFINITY).ray;
        if depth >= ROULETTE_DEPTH {
            let m = beta.max_element();
            if m < 1.0 {
                let q = 1.0 - m;
                if u.choice.1 < q {
                    break;
                }
                beta /= 1.0 - q;
            }
        }
    }
    if l.is_finite() { l } else { DVec3::ZERO }
}

/// What a path that leaves the scene along `dir` picks up. Camera rays and delta
/// continuations see what the direct mode shows (the filtered map, or the background where
/// the map is hidden from the camera); a smooth BSDF sample sees the piecewise-constant map
/// the light samples are drawn from, weighted against them.
#[inline]
fn escaped(shading: &Shading, env: Option<&Environment>, dir: DVec3, depth: u32, bsdf_pdf: Option<f64>) -> DVec3 {
    match (env, bsdf_pdf) {
        (Some(env), None) if env.visible || depth > 0 => env.map.radiance_filtered(dir).as_dvec3(),
        (Some(env), Some(pdf)) => {
            env.map.radiance(dir).as_dvec3() * power_heuristic(pdf, env.distribution.pdf(&env.map, dir))
        }
        // A constant background has no light-sampling strategy: weight one.
        _ => shading.background,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::Analysis;
    use crate::camera::Camera;
    use crate::geometry::bezier_patch::BezierPatch;
    use crate::render::FrameSetup;
    use crate::scene::{Geometry, ScenePatch};
    use crate::trace_scene::GeometrySettings;

    #[test]
    fn an_analysis_shows_whichever_integrator_traces_it() {
        // A bulging bicubic under 6 zebra bars fixed in the world, 4 samples per pixel: the
        // path integrator's sums are the direct mode's (the analysis colours), not light.
        let mut cp = [DVec3::ZERO; 16];
        for j in 0..4 {
            for i in 0..4 {
                let (x, y) = (i as f64 / 3.0 - 0.5, j as f64 / 3.0 - 0.5);
                cp[4 * j + i] = DVec3::new(x, y, 0.6 * (1.0 - 4.0 * x * x) * (1.0 - 4.0 * y * y));
            }
        }
        let patches = vec![ScenePatch { patch: BezierPatch::new(cp).into(), material: 0 }];
        let mut scene = Scene::from(Geometry { patches, ..Default::default() });
        let ts = TraceScene::build(&scene, &GeometrySettings::default());
        let camera = Camera::look_at(DVec3::new(0.3, -0.4, 2.5), DVec3::ZERO, DVec3::Y, 35.0);
        let Some(Analysis::Zebra(mut z)) = Analysis::named("zebra") else { panic!("zebra") };
        (z.follow_camera, z.direction, z.count) = (false, DVec3::X, 6);
        let (w, h, spp) = (24, 18, 4);
        scene.shading.analysis = Some(Analysis::Zebra(z).resolve(&ts, &camera, w, h));
        let f = FrameSetup::new(&scene, &camera, w, h, spp);
        let (mut bright, mut dark) = (0, 0);
        for y in 0..h {
            for x in 0..w {
                let direct = crate::render::pixel_sum(&ts, &scene, &f, x, y, 0, spp);
                let path = super::super::pixel_sum(&ts, &scene, &f, x, y, 0, spp);
                assert_eq!(path, direct, "pixel ({x}, {y})");
                bright += (direct == DVec3::splat(0.92 * spp as f64)) as usize;
                dark += (direct == DVec3::splat(0.03 * spp as f64)) as usize;
            }
        }
        assert!(bright > 20 && dark > 20, "both kinds of stripe seen whole: {bright} {dark}");
        // Without the analysis the path integrator lights the patch: neither stripe's value.
        scene.shading.analysis = None;
        let lit = super::super::pixel_sum(&ts, &scene, &f, w / 2, h / 2, 0, spp);
        assert!(lit != DVec3::splat(0.92 * spp as f64) && lit != DVec3::splat(0.03 * spp as f64), "{lit}");
    }

    #[test]
    fn the_power_heuristic_sums_to_one_over_two_strategies() {
        for (a, b) in [(1.0, 1.0), (0.3, 7.0), (5.0, 0.0), (1e-30, 1e-31)] {
            assert!((power_heuristic(a, b) + power_heuristic(b, a) - 1.0).abs() < 1e-12, "{a} {b}");
        }
        assert_eq!(power_heuristic(0.0, 0.0), 0.0);
        assert_eq!(power_heuristic(f64::INFINITY, 1.0), 1.0);
        assert!((power_heuristic(3.0, 1.0) - 0.9).abs() < 1e-12);
    }
}
