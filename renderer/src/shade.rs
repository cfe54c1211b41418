//! Shading: Phong (Phong 1975, Blinn's half-vector form) for plain materials, the paper's
//! shaders (car paint, glass, mirror: section 3) for the others, lit by point and
//! directional lights and by the environment's directional light samples (section 4.1),
//! all with shadow rays; specular continuations are traced recursively up to a depth, and
//! paths whose weight falls below a threshold end (section 3.2).

use glam::DVec3;

use crate::environment::samples::LightSample;
use crate::material::Reflect;
use crate::material::bsdf::{Bsdf, absorption};
use crate::material::btf::surface::{BtfPoint, patch_mapping, planar_mapping, triangle_mapping};
use crate::material::optics::{fresnel_dielectric, reflect};
use crate::math::Ray;
use crate::pixel_aux::PixelAux;
use crate::sampling::mix64;
use crate::scene::{Light, Scene};
use crate::trace_scene::{Hit, HitKind, TraceScene};

/// Recursion ends at this depth or when a path carries less than `MIN_WEIGHT`.
pub const MAX_DEPTH: u32 = 6;
pub const MIN_WEIGHT: f64 = 0.01;

/// The lights used when a scene names none: a key light over the camera's shoulder and a
/// dimmer fill light from the other side.
pub fn default_lights(view_dir: DVec3, up: DVec3) -> Vec<Light> {
    let right = view_dir.cross(up).normalize_or(DVec3::X);
    vec![
        Light::Directional { towards: (-view_dir + up * 0.8 - right * 0.6).normalize(), intensity: DVec3::splat(0.85) },
        Light::Directional { towards: (-view_dir + right * 0.9 + up * 0.2).normalize(), intensity: DVec3::splat(0.3) },
    ]
}

/// Which of the environment's light samples a camera sample uses. Alone (`sets == 1`):
/// `env.samples` of a fresh set seeded by `seed`. Interleaved (paper section 4.2, Keller &
/// Heidrich 2001): part `set` of a set `sets` times as large that the `sets` pixels of a
/// block share, each part carrying `sets` times its power, so that every part alone is a
/// consistent estimate and the parts together are the whole set.
///
/// A pick also carries the camera sample's budget: at most `lights` of the environment's
/// samples per surface (the interactive preview takes 1) and paths at most `depth` surfaces
/// long ([`MAX_DEPTH`] for the full image).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightPick {
    pub seed: u64,
    pub sets: u32,
    pub set: u32,
    pub lights: u32,
    pub depth: u32,
}

impl LightPick {
    pub fn alone(seed: u64) -> Self {
        Self::new(seed, 1, 0)
    }

    /// Part `set` of `sets`, with the full budget.
    pub fn new(seed: u64, sets: u32, set: u32) -> Self {
        Self { seed, sets, set, lights: u32::MAX, depth: MAX_DEPTH }
    }

    /// The environment's light samples per camera sample under this pick's budget.
    pub fn count(&self, env: &crate::scene::Environment) -> usize {
        env.samples.min(self.lights) as usize
    }

    /// Which of the `k * sets` samples of the whole set are this pick's part, for `k`
    /// samples a camera sample.
    pub fn part(&self, k: usize) -> std::ops::Range<usize> {
        let first = k * (self.set as usize % self.sets.max(1) as usize);
        first..first + k
    }

    /// Samples `range` of the whole set, as the renderer draws them (each with the power of
    /// one sample of the whole set; a part alone is scaled by `sets`).
    pub fn samples(&self, env: &crate::scene::Environment, range: std::ops::Range<usize>) -> Vec<LightSample> {
        let n = self.count(env) * self.sets.max(1) as usize;
        env.distribution.samples(&env.map, n, range.start, range.len(), self.seed | 1)
    }
}

/// What the discontinuity buffer needs of a camera sample besides its radiance: the
/// environment's direct light at the first surface as the untextured material would reflect
/// it (`light`), and the factor the texture makes of it (`albedo`, one without a texture), so
/// that the filter smooths light and never texture: `light * albedo` is what the radiance
/// holds; and which surface that is (`hit`), so that the filter takes a sample's light only
/// where it fell on the surface the pixel is filtered as.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Split {
    pub light: DVec3,
    pub albedo: DVec3,
    pub hit: PixelAux,
}

impl Default for Split {
    fn default() -> Self {
        Self { light: DVec3::ZERO, albedo: DVec3::ONE, hit: PixelAux::BACKGROUND }
    }
}

/// Radiance arriving along `ray` (linear RGB); `key` seeds the environment's light samples
/// (a fresh, reproducible set per pixel and camera sample).
pub fn radiance(ts: &TraceScene, scene: &Scene, lights: &[Light], ray: &Ray, key: u64) -> DVec3 {
    trace(ts, scene, lights, ray, LightPick::alone(key), 0, DVec3::ONE, None)
}

/// As [`radiance`] with the light samples `pick` names, and the first surface's environment
/// light kept in `split` for the discontinuity buffer.
pub fn radiance_split(
    ts: &TraceScene,
    scene: &Scene,
    lights: &[Light],
    ray: &Ray,
    pick: LightPick,
    split: &mut Split,
) -> DVec3 {
    *split = Split::default();
    trace(ts, scene, lights, ray, pick, 0, DVec3::ONE, Some(split))
}

/// Keeps the first surface's environment light: `e` as shaded, `plain` as the untextured
/// material would reflect it, and `texel`, the texture's factor, where no light came.
fn keep(split: Option<&mut Split>, e: DVec3, plain: DVec3, texel: DVec3) {
    if let Some(s) = split {
        let ratio = |a: f64, b: f64, t: f64| if b > 0.0 { a / b } else { t };
        s.light = plain;
        s.albedo = DVec3::new(ratio(e.x, plain.x, texel.x), ratio(e.y, plain.y, texel.y), ratio(e.z, plain.z, texel.z));
    }
}

#[allow(clippy::too_many_arguments)]
fn trace(
    ts: &TraceScene,
    scene: &Scene,
    lights: &[Light],
    ray: &Ray,
    key: LightPick,
    depth: u32,
    weight: DVec3,
    mut split: Option<&mut Split>,
) -> DVec3 {
    if let Some(a) = &scene.shading.analysis {
        // Surface analysis: the first hit's colour by its derivatives, nothing lit.
        let hit = ts.intersect(ray);
        if let (Some(sp), Some(h)) = (split.as_deref_mut(), &hit) {
            let s = ts.surface(h);
            sp.hit = PixelAux::at(h, &s, ray.dir, scene.shading.material_index(s.material));
        }
        return crate::analysis::shade(a, ts, scene, ray, hit.as_ref());
    }
    let Some(hit) = ts.intersect(ray) else { return backdrop(scene, ray.dir, depth) };
    let s = ts.surface(&hit);
    let material = scene.shading.material_index(s.material);
    if let Some(sp) = split.as_deref_mut() {
        sp.hit = PixelAux::at(&hit, &s, ray.dir, material);
    }
    let m = &scene.shading.materials[material as usize];
    let dir = ray.dir.normalize();
    let view = -dir;
    // Two-sided: shade the side the ray sees.
    let n = if s.normal.dot(view) < 0.0 { -s.normal } else { s.normal };
    let ng = if s.geometric_normal.dot(view) < 0.0 { -s.geometric_normal } else { s.geometric_normal };
    let visible = |wi: DVec3, dist: f64| !ts.occluded_departing(&ts.leave(&hit, ng, wi, dist * (1.0 - 1e-9)));
    if let Bsdf::ShadowCatcher { shadow, reflection } = m.bsdf {
        let c =
            ShadowCatcher { shadow, reflection }.shade(ts, scene, lights, (ray, &hit, ng), key, depth, weight, split);
        return if c.is_finite() { c } else { DVec3::ZERO };
    }
    // A texture scales the diffuse reflectance.
    let texel = m.texture.as_ref().map(|t| t.sample(s.uv));
    let bsdf = texel.map_or(m.bsdf, |t| m.bsdf.map_diffuse(|d| d * t));
    let surf = Reflector::at(scene, ts, &hit, &bsdf, (n, view), key.seed);
    let mut c = bsdf.ambient() * scene.shading.ambient;
    for (wi, dist, e) in light_rays(lights, hit.point) {
        let f = surf.direct(n, view, wi);
        if f != DVec3::ZERO && visible(wi, dist) {
            // The lights' intensity convention: a white Lambertian facing a unit light is 1.
            c += e * f * std::f64::consts::PI;
        }
    }
    if let Some(env) = &scene.shading.environment {
        let (e, plain) = match texel {
            None => {
                let [e] = environment_light(env, [&surf], n, view, key, &visible);
                (e, e)
            }
            // The diffuse lobe apart, so the filter sees the light without the texture.
            Some(t) => {
                let (d, rest) = m.bsdf.split_diffuse();
                let [d, rest] = environment_light(env, [&d, &rest], n, view, key, &visible);
                (d * t + rest, d + rest)
            }
        };
        keep(split, e, plain, texel.unwrap_or(DVec3::ONE));
        c += e;
    }
    if depth + 1 < key.depth {
        for k in bsdf.specular(dir, s.normal) {
            let w = weight * k.weight;
            if w.max_element() < MIN_WEIGHT {
                continue;
            }
            // Leave from the side the continuation goes to.
            let side = if k.dir.dot(ng) >= 0.0 { ng } else { -ng };
            let next = ts.leave(&hit, side, k.dir, f64::INFINITY).ray;
            let mut l = trace(ts, scene, lights, &next, key, depth + 1, w, None);
            if let (true, Bsdf::Glass { tint, thin: false, .. }) = (k.transmits, bsdf) {
                // Inside solid glass: Beer-Lambert over the distance to the next surface.
                if let Some(h) = ts.intersect(&next) {
                    l *= absorption(tint, h.t * next.dir.length());
                }
            }
            c += k.weight * l;
        }
    }
    if c.is_finite() { c } else { DVec3::ZERO }
}

/// What a ray that leaves the scene along `dir` sees: the environment map (a camera ray only
/// where the map is the visible background), else the background colour.
fn backdrop(scene: &Scene, dir: DVec3, depth: u32) -> DVec3 {
    match &scene.shading.environment {
        Some(env) if env.visible || depth > 0 => env.map.radiance_filtered(dir).as_dvec3(),
        _ => scene.shading.background,
    }
}

/// [`Bsdf::ShadowCatcher`]'s shading (Debevec 1998's differential rendering, with the local
/// scene's own radiance left out): the backdrop behind the surface times
/// `1 - shadow (1 - V)`, where `V` is the fraction of the lights' and the environment
/// samples' cosine-weighted irradiance that reaches the surface unshadowed, plus the
/// reflection of the scene's other surfaces (not of the environment, which the backdrop
/// already is) weighted by `reflection` times Fresnel's (index 1.5).
struct ShadowCatcher {
    shadow: f64,
    reflection: f64,
}

impl ShadowCatcher {
    #[allow(clippy::too_many_arguments)]
    fn shade(
        &self,
        ts: &TraceScene,
        scene: &Scene,
        lights: &[Light],
        (ray, hit, ng): (&Ray, &Hit, DVec3),
        key: LightPick,
        depth: u32,
        weight: DVec3,
        split: Option<&mut Split>,
    ) -> DVec3 {
        let dir = ray.dir.normalize();
        let behind = backdrop(scene, dir, depth);
        let visible = |wi: DVec3, dist: f64| !ts.occluded_departing(&ts.leave(hit, ng, wi, dist * (1.0 - 1e-9)));
        let (mut lit, mut all) = (0.0, 0.0);
        let mut add = |wi: DVec3, dist: f64, e: f64| {
            let cos = ng.dot(wi);
            if cos > 0.0 && e > 0.0 {
                all += e * cos;
                if visible(wi, dist) {
                    lit += e * cos;
                }
            }
        };
        for (wi, dist, e) in light_rays(lights, hit.point) {
            add(wi, dist, luminance(e));
        }
        if let Some(env) = &scene.shading.environment {
            for ls in key.samples(env, key.part(key.count(env))) {
                add(ls.dir, f64::INFINITY, luminance(ls.power));
            }
        }
        let unshadowed = if all > 0.0 { lit / all } else { 1.0 };
        let scale = behind * self.shadow.clamp(0.0, 1.0);
        let mut c = behind - scale + scale * unshadowed;
        // The discontinuity buffer smooths the unshadowed fraction, the noisy part.
        keep(split, scale * unshadowed, DVec3::splat(unshadowed), scale);
        if self.reflection > 0.0 && depth + 1 < key.depth {
            let cos = -dir.dot(ng);
            let w = self.reflection.min(1.0) * fresnel_dielectric(cos.abs(), 1.0, 1.5);
            if (weight * w).max_element() >= MIN_WEIGHT {
                let next = ts.leave(hit, ng, reflect(dir, ng), f64::INFINITY).ray;
                let other = ts.intersect(&next).map(|h| ts.surface(&h).material);
                let catcher = |mat: u32| {
                    let m = &scene.shading.materials[scene.shading.material_index(mat) as usize];
                    matches!(m.bsdf, Bsdf::ShadowCatcher { .. })
                };
                if other.is_some_and(|mat| !catcher(mat)) {
                    let l = trace(ts, scene, lights, &next, key, depth + 1, weight * w, None);
                    c = c * (1.0 - w) + l * w;
                }
            }
        }
        c
    }
}

/// Rec. 709 luminance of a linear RGB value.
fn luminance(c: DVec3) -> f64 {
    c.dot(DVec3::new(0.2126, 0.7152, 0.0722))
}

/// Direction towards each light, its distance, and the irradiance it brings.
pub(crate) fn light_rays(lights: &[Light], p: DVec3) -> impl Iterator<Item = (DVec3, f64, DVec3)> + '_ {
    lights.iter().map(move |l| match l {
        Light::Directional { towards, intensity } => (towards.normalize(), f64::INFINITY, *intensity),
        Light::Point { position, intensity } => {
            let d = *position - p;
            let r2 = d.length_squared().max(1e-300);
            (d / r2.sqrt(), r2.sqrt(), *intensity / r2)
        }
    })
}

/// The environment's light samples for this camera sample, each a directional light with a
/// shadow ray (paper section 4.1), reflected by each of `lobes` (one shadow ray per sample
/// for all of them).
fn environment_light<const K: usize>(
    env: &crate::scene::Environment,
    lobes: [&dyn Reflect; K],
    n: DVec3,
    view: DVec3,
    key: LightPick,
    visible: &impl Fn(DVec3, f64) -> bool,
) -> [DVec3; K] {
    let sets = key.sets.max(1) as usize;
    let mut c = [DVec3::ZERO; K];
    for ls in key.samples(env, key.part(key.count(env))) {
        let f = lobes.map(|l| l.direct(n, view, ls.dir));
        if f.iter().any(|f| *f != DVec3::ZERO) && visible(ls.dir, f64::INFINITY) {
            for (c, f) in c.iter_mut().zip(f) {
                *c += ls.power * f;
            }
        }
    }
    c.map(|c| c * sets as f64)
}

/// What a hit reflects light with: its shader, or its BTF at the hit point.
pub enum Reflector<'a> {
    Bsdf(&'a Bsdf),
    Btf(BtfPoint<'a>),
}

impl<'a> Reflector<'a> {
    /// The reflector at `hit`, with `n` the shading normal on the viewer's side and `wo`
    /// the unit direction to the viewer.
    /// `seed` (the camera sample's) picks a BTF's texel, mixed with the hit point so that
    /// neighbouring pixels choose independently.
    pub fn at(
        scene: &'a Scene,
        ts: &TraceScene,
        hit: &Hit,
        shader: &'a Bsdf,
        (n, wo): (DVec3, DVec3),
        seed: u64,
    ) -> Self {
        let Bsdf::Btf { btf, mapping } = shader else { return Reflector::Bsdf(shader) };
        let Some(btf) = scene.shading.btfs.get(*btf as usize) else { return Reflector::Bsdf(shader) };
        let frame = match hit.kind {
            HitKind::Patch { patch, u, v, .. } => {
                let dpdu = ts.patches[patch as usize].eval_derivs(u, v).du;
                patch_mapping(mapping, u, v, dpdu, n)
            }
            HitKind::Triangle { index, b1, b2 } => ts
                .triangle_uv(index as usize)
                .and_then(|uv| triangle_mapping(mapping, &ts.triangles[index as usize].v, &uv, (b1, b2), n))
                .unwrap_or_else(|| planar_mapping(mapping, hit.point, n)),
        };
        let p = hit.point;
        let h = mix64(seed ^ mix64(p.x.to_bits() ^ p.y.to_bits().rotate_left(21) ^ p.z.to_bits().rotate_left(42)));
        let u = (h >> 11) as f64 / (1u64 << 53) as f64;
        Reflector::Btf(BtfPoint::new(btf, mapping.scheme, frame, n, wo, u))
    }
}

impl Reflect for Reflector<'_> {
    #[inline]
    fn direct(&self, n: DVec3, wo: DVec3, wi: DVec3) -> DVec3 {
        match self {
            Reflector::Bsdf(s) => s.direct(n, wo, wi),
            Reflector::Btf(b) => b.direct(n, wo, wi),
        }
    }
}
