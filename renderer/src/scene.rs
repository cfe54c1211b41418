//! The scene description the renderer traces: patches, triangles, materials, lights, camera.
//! File formats live in the `import` crate; this is only the data.

use std::ops::Range;
use std::sync::Arc;

use glam::{DVec2, DVec3};

use crate::camera::Camera;
use crate::environment::EnvMap;
use crate::environment::samples::LightDistribution;
use crate::geometry::patch::Patch;
use crate::geometry::triangle::Triangle;
use crate::material::bsdf::Bsdf;
use crate::material::btf::Btf;
use crate::material::texture::Texture;
use crate::trim::{PatchTrim, TrimSurface};

/// A material: its scattering function and an optional texture.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    pub name: String,
    pub bsdf: Bsdf,
    /// An image texture scaling the diffuse reflectance ([`Bsdf::diffuse`]: Phong and car
    /// paint), looked up at the surface's `(u, v)`.
    pub texture: Option<Texture>,
}

impl Default for Material {
    fn default() -> Self {
        Self { name: "default".into(), bsdf: Bsdf::default(), texture: None }
    }
}

/// HDR environment lighting: the map that rays leaving the scene see, and `samples`
/// directional light samples of it per camera sample (paper section 4.1), a fresh set for
/// every sample index so that accumulation converges to the whole map.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(from = "crate::codec::EnvironmentData")]
pub struct Environment {
    pub map: Arc<EnvMap>,
    /// Derived from the map: rebuilt on decoding, not encoded.
    #[serde(skip_serializing)]
    pub distribution: Arc<LightDistribution>,
    pub samples: u32,
    /// Whether camera rays that miss show the map (else the background colour); reflections,
    /// refractions and the lighting see it either way.
    pub visible: bool,
}

impl Environment {
    pub fn new(map: EnvMap, samples: u32) -> Self {
        let distribution = Arc::new(LightDistribution::new(&map));
        Self { map: Arc::new(map), distribution, samples, visible: true }
    }
}

impl PartialEq for Environment {
    fn eq(&self, o: &Self) -> bool {
        self.map == o.map && self.samples == o.samples && self.visible == o.visible
    }
}

#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Light {
    /// Light arriving from direction `towards` (unit, pointing to the light), radiance
    /// scaled by `intensity`.
    Directional { towards: DVec3, intensity: DVec3 },
    /// A point light with inverse-square falloff.
    Point { position: DVec3, intensity: DVec3 },
}

#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScenePatch {
    pub patch: Patch,
    pub material: u32,
}

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneTriangle {
    pub tri: Triangle,
    /// Vertex normals for smooth shading, if the mesh has them.
    pub normals: Option<[DVec3; 3]>,
    /// Texture coordinates of the vertices (OBJ `vt`), if the mesh has them.
    pub uv: Option<[DVec2; 3]>,
    pub material: u32,
}

/// A scene: what is traced ([`Geometry`], shared: a shading edit copies none of it), how it
/// looks ([`Shading`]) and where it is seen from. It reads as its geometry (`scene.patches`);
/// [`Scene::geometry_mut`] copies the geometry first if another scene shares it.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scene {
    pub geometry: Arc<Geometry>,
    pub shading: Shading,
    /// `None`: frame the geometry.
    pub camera: Option<Camera>,
}

/// What is traced: the `TraceScene` is built from this alone.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Geometry {
    pub patches: Vec<ScenePatch>,
    pub triangles: Vec<SceneTriangle>,
    /// Trimmed surfaces: loops in each surface's `(s, t)` domain ([`crate::trim`]).
    pub trim_surfaces: Vec<TrimSurface>,
    /// Which patches are trimmed, by which surface, over which `(s, t)` rectangle (at most one
    /// entry per patch; patches without one are untrimmed).
    pub patch_trims: Vec<PatchTrim>,
    /// The named pieces the workbench lists, hides and moves (scene objects, IGES groups).
    /// Geometry in no part belongs to an implicit unnamed one.
    pub parts: Vec<Part>,
    /// Where runs of patches came from, sorted by `patches.start` ([`Scene::origin_of`]).
    pub origins: Vec<PatchOrigin>,
}

/// How the geometry looks: what a shading edit changes, and all that a worker that has built
/// the geometry is sent for it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Shading {
    pub materials: Vec<Material>,
    /// The material of each material slot, the index a patch or triangle carries; empty: slot
    /// `i` is material `i`. Assigning a material to a part rewrites this table alone, so the
    /// built geometry stays as it is.
    pub slots: Vec<u32>,
    pub lights: Vec<Light>,
    pub background: DVec3,
    pub ambient: DVec3,
    /// HDR environment lighting; `None`: the background colour and the lights only.
    pub environment: Option<Environment>,
    /// Cutting planes: what lies in front of any of them is not seen by primary rays.
    pub clip_planes: Vec<ClipPlane>,
    /// Alternative material sets the workbench switches between ([`Variant::apply`]).
    pub variants: Vec<Variant>,
    /// The compressed BTFs that `Bsdf::Btf` materials name by index.
    #[serde(with = "crate::codec::btfs")]
    pub btfs: Vec<Arc<Btf>>,
    /// A surface analysis mode (zebra, curvature, isoparms, draft): camera rays show it in
    /// place of the lit image ([`crate::analysis`]); `None`: lit.
    pub analysis: Option<crate::analysis::Analysis>,
    /// Radiance each material emits from both sides, by material index (missing: none):
    /// area light that the path-traced integrator ([`crate::integrator`]) finds by its BSDF
    /// samples; the direct-lighting mode does not see it.
    pub emission: Vec<DVec3>,
}

impl Shading {
    /// The index of the material in slot `slot`.
    #[inline]
    pub fn material_index(&self, slot: u32) -> u32 {
        self.slots.get(slot as usize).copied().unwrap_or(slot)
    }

    /// The material in slot `slot` (of a validated scene).
    #[inline]
    pub fn material(&self, slot: u32) -> &Material {
        &self.materials[self.material_index(slot) as usize]
    }

    /// How many slots geometry may name.
    pub fn slot_count(&self) -> usize {
        if self.slots.is_empty() { self.materials.len() } else { self.slots.len() }
    }
}

impl Scene {
    pub fn new(geometry: Geometry, shading: Shading) -> Scene {
        Scene { geometry: Arc::new(geometry), shading, camera: None }
    }
}

impl From<Geometry> for Scene {
    /// The geometry with the default shading (one default material) and no camera.
    fn from(geometry: Geometry) -> Scene {
        Scene::new(geometry, Shading::default())
    }
}

impl std::ops::Deref for Scene {
    type Target = Geometry;

    fn deref(&self) -> &Geometry {
        &self.geometry
    }
}

/// A cutting plane through `point`: the half-space its `normal` points into ("in front") is
/// cut away from primary rays by shortening their `[t_min, t_max]` interval, so the surfaces
/// behind it show as they are (their shading and shadows are unchanged).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ClipPlane {
    pub point: DVec3,
    pub normal: DVec3,
}

impl ClipPlane {
    /// `ray` with its interval cut to the kept half-space `(p - point) . normal <= 0`; the
    /// interval is empty (`t_min > t_max`) where the ray runs wholly in front.
    pub fn clip(&self, mut ray: crate::math::Ray) -> crate::math::Ray {
        let a = (ray.origin - self.point).dot(self.normal);
        let b = ray.dir.dot(self.normal);
        if b == 0.0 {
            if a > 0.0 {
                ray.t_max = f64::NEG_INFINITY;
            }
        } else if b > 0.0 {
            ray.t_max = ray.t_max.min(-a / b);
        } else {
            ray.t_min = ray.t_min.max(-a / b);
        }
        ray
    }
}

/// `ray` cut by every plane of `planes`.
pub fn clip_ray(planes: &[ClipPlane], ray: crate::math::Ray) -> crate::math::Ray {
    planes.iter().fold(ray, |r, p| p.clip(r))
}

/// A named alternative material set: each `(index, material)` replaces material `index`.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Variant {
    pub name: String,
    pub materials: Vec<(u32, Material)>,
}

impl Variant {
    /// `materials` with this variant's replacements (indices out of range are ignored).
    pub fn apply(&self, materials: &mut [Material]) {
        for (i, m) in &self.materials {
            if let Some(slot) = materials.get_mut(*i as usize) {
                *slot = m.clone();
            }
        }
    }
}

/// A named piece of the scene: a scene-file object, an IGES group or named entity.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Part {
    pub name: String,
    pub patches: Vec<Range<u32>>,
    pub triangles: Vec<Range<u32>>,
}

/// [`PatchOrigin::entity`] of a STEP `ADVANCED_FACE` (its `de_line` is the instance's `#N`).
pub const STEP_ADVANCED_FACE: i32 = -1;
/// [`PatchOrigin::entity`] of a STEP `FACE_SURFACE`.
pub const STEP_FACE_SURFACE: i32 = -2;

/// The source of a run of patches, for the patch inspector: one IGES surface (or one
/// patch file) and what its conversion did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PatchOrigin {
    pub patches: Range<u32>,
    pub file: String,
    /// IGES entity type (128, 144, 120, ...) and its directory-entry line; 0 for other files;
    /// for a STEP face [`STEP_ADVANCED_FACE`] or [`STEP_FACE_SURFACE`], `de_line` its `#N`.
    pub entity: i32,
    pub de_line: usize,
    /// The entity's name (406 or the DE label), or the object's name.
    pub name: String,
    /// Degree in u and v of the source surface (3, 3 for Bézier files).
    pub degree: (u32, u32),
    pub rational: bool,
    /// Bézier pieces from knot insertion (before subdivision to meet the tolerance).
    pub pieces: u32,
    /// Whether the patches approximate the source (degree reduction or a rational surface)
    /// rather than represent it exactly.
    pub approximated: bool,
    /// Measured conversion error, model units (0 where exact).
    pub max_error: f64,
}

impl Default for Shading {
    fn default() -> Self {
        Self {
            materials: vec![Material::default()],
            slots: Vec::new(),
            lights: Vec::new(),
            background: DVec3::new(0.05, 0.06, 0.08),
            ambient: DVec3::splat(0.05),
            environment: None,
            clip_planes: Vec::new(),
            variants: Vec::new(),
            btfs: Vec::new(),
            analysis: None,
            emission: Vec::new(),
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SceneError {
    #[error("the scene has no geometry")]
    Empty,
    #[error("patch {index} has a NaN or infinite control point")]
    NonFinitePatch { index: usize },
    #[error("triangle {index} has a NaN or infinite vertex")]
    NonFiniteTriangle { index: usize },
    #[error("{what} {index} names material {material}, but there are {count} materials")]
    BadMaterial { what: &'static str, index: usize, material: u32, count: usize },
    #[error("light {index} is not finite or has a zero direction")]
    BadLight { index: usize },
    #[error("patch trim {index}: {reason}")]
    BadTrim { index: usize, reason: String },
    #[error("trim surface {index} has a NaN or infinite point or a segment of bad degree")]
    BadTrimSurface { index: usize },
    #[error("material {material} names BTF {btf}, but there are {count} BTFs")]
    BadBtf { material: usize, btf: u32, count: usize },
    #[error("{what} is {value}: it must be finite (below 3.4e38, where the renderer keeps it in f32) and not negative")]
    BadValue { what: String, value: String },
}

impl Scene {
    /// Checks what the renderer relies on: some geometry, finite numbers, valid indices.
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.patches.is_empty() && self.triangles.is_empty() {
            return Err(SceneError::Empty);
        }
        let count = self.shading.slot_count();
        if let Some(slot) = self.shading.slots.iter().position(|&m| m as usize >= self.shading.materials.len()) {
            let (material, count) = (self.shading.slots[slot], self.shading.materials.len());
            return Err(SceneError::BadMaterial { what: "material slot", index: slot, material, count });
        }
        for (index, p) in self.patches.iter().enumerate() {
            if !p.patch.is_finite() {
                return Err(SceneError::NonFinitePatch { index });
            }
            if p.material as usize >= count {
                return Err(SceneError::BadMaterial { what: "patch", index, material: p.material, count });
            }
        }
        for (index, t) in self.triangles.iter().enumerate() {
            if !t.tri.v.iter().all(|v| v.is_finite()) {
                return Err(SceneError::NonFiniteTriangle { index });
            }
            if t.material as usize >= count {
                return Err(SceneError::BadMaterial { what: "triangle", index, material: t.material, count });
            }
        }
        for (index, l) in self.shading.lights.iter().enumerate() {
            let ok = match l {
                Light::Directional { towards, intensity } => {
                    towards.is_finite() && towards.length() > 0.0 && intensity.is_finite()
                }
                Light::Point { position, intensity } => position.is_finite() && intensity.is_finite(),
            };
            if !ok {
                return Err(SceneError::BadLight { index });
            }
        }
        // Radiometric values: finite in the f32 the film accumulates in, and not negative.
        let radiometric = |what: String, v: DVec3| {
            let ok = v.as_vec3().is_finite() && v.min_element() >= 0.0;
            if ok {
                Ok(())
            } else {
                Err(SceneError::BadValue { what, value: format!("[{:e}, {:e}, {:e}]", v.x, v.y, v.z) })
            }
        };
        radiometric("the background".into(), self.shading.background)?;
        radiometric("the ambient light".into(), self.shading.ambient)?;
        for (index, l) in self.shading.lights.iter().enumerate() {
            let (Light::Directional { intensity, .. } | Light::Point { intensity, .. }) = l;
            radiometric(format!("light {index}'s intensity"), *intensity)?;
        }
        for (material, e) in self.shading.emission.iter().enumerate() {
            radiometric(format!("material {material}'s emission"), *e)?;
        }
        for (material, m) in self.shading.materials.iter().enumerate() {
            let values = match m.bsdf {
                Bsdf::Phong { diffuse, specular, shininess } => {
                    vec![("diffuse", diffuse), ("specular", specular), ("shininess", DVec3::splat(shininess))]
                }
                Bsdf::CarPaint { base, flake, flake_shininess, coat_ior } => vec![
                    ("base", base),
                    ("flake", flake),
                    ("flake_shininess", DVec3::splat(flake_shininess)),
                    ("ior", DVec3::splat(coat_ior)),
                ],
                Bsdf::Glass { ior, tint, .. } => vec![("tint", tint), ("ior", DVec3::splat(ior))],
                Bsdf::Mirror { tint } => vec![("tint", tint)],
                Bsdf::Btf { .. } => Vec::new(),
                Bsdf::ShadowCatcher { shadow, reflection } => {
                    vec![("shadow", DVec3::splat(shadow)), ("reflection", DVec3::splat(reflection))]
                }
            };
            for (what, v) in values {
                radiometric(format!("material {material} ({})'s {what}", m.name), v)?;
            }
            if let Bsdf::Btf { btf, .. } = m.bsdf
                && btf as usize >= self.shading.btfs.len()
            {
                return Err(SceneError::BadBtf { material, btf, count: self.shading.btfs.len() });
            }
        }
        self.validate_trims()
    }

    /// The geometry to change, copied first if another scene shares it.
    pub fn geometry_mut(&mut self) -> &mut Geometry {
        Arc::make_mut(&mut self.geometry)
    }

    /// Appends `other`'s geometry and materials (material indices are shifted).
    pub fn append(&mut self, other: Scene) {
        let Scene { geometry, shading: mut o, camera: _ } = other;
        let other = Arc::unwrap_or_clone(geometry);
        let base = self.shading.materials.len() as u32;
        // The geometry's slots shift by this scene's slot count, the other's table by its
        // material count (tables made whole where either scene has one).
        let slot_base = self.shading.slot_count() as u32;
        if !(self.shading.slots.is_empty() && o.slots.is_empty()) {
            for sh in [&mut self.shading, &mut o] {
                if sh.slots.is_empty() {
                    sh.slots = (0..sh.materials.len() as u32).collect();
                }
            }
            self.shading.slots.extend(o.slots.iter().map(|m| m + base));
        }
        let sh = &mut self.shading;
        // Emission is by material index: the other's follows this scene's materials.
        if !o.emission.is_empty() {
            sh.emission.resize(base as usize, DVec3::ZERO);
            sh.emission.extend(o.emission);
        }
        let btf_base = sh.btfs.len() as u32;
        sh.btfs.extend(o.btfs);
        sh.materials.extend(o.materials.into_iter().map(|mut m| {
            if let Bsdf::Btf { btf, .. } = &mut m.bsdf {
                *btf += btf_base;
            }
            m
        }));
        sh.lights.extend(o.lights);
        sh.clip_planes.extend(o.clip_planes);
        sh.variants.extend(
            o.variants
                .into_iter()
                .map(|v| Variant { materials: v.materials.into_iter().map(|(i, m)| (i + base, m)).collect(), ..v }),
        );
        if sh.environment.is_none() {
            sh.environment = o.environment;
        }
        let g = self.geometry_mut();
        let (patch_base, surface_base) = (g.patches.len() as u32, g.trim_surfaces.len() as u32);
        let triangle_base = g.triangles.len() as u32;
        let shift = |r: &Range<u32>, by: u32| r.start + by..r.end + by;
        g.parts.extend(other.parts.into_iter().map(|p| Part {
            name: p.name,
            patches: p.patches.iter().map(|r| shift(r, patch_base)).collect(),
            triangles: p.triangles.iter().map(|r| shift(r, triangle_base)).collect(),
        }));
        g.origins
            .extend(other.origins.into_iter().map(|o| PatchOrigin { patches: shift(&o.patches, patch_base), ..o }));
        g.trim_surfaces.extend(other.trim_surfaces);
        g.patch_trims.extend(other.patch_trims.into_iter().map(|mut t| {
            t.patch += patch_base;
            t.surface += surface_base;
            t
        }));
        g.patches.extend(other.patches.into_iter().map(|mut p| {
            p.material += slot_base;
            p
        }));
        g.triangles.extend(other.triangles.into_iter().map(|mut t| {
            t.material += slot_base;
            t
        }));
    }
}

impl Geometry {
    fn validate_trims(&self) -> Result<(), SceneError> {
        for (index, t) in self.trim_surfaces.iter().enumerate() {
            if !t
                .loops
                .iter()
                .flat_map(|l| &l.segments)
                .all(|s| (1..=crate::trim::MAX_DEGREE).contains(&s.degree()) && s.is_finite())
            {
                return Err(SceneError::BadTrimSurface { index });
            }
        }
        let mut seen = vec![false; self.patches.len()];
        for (index, t) in self.patch_trims.iter().enumerate() {
            let bad = |reason: String| Err(SceneError::BadTrim { index, reason });
            if t.patch as usize >= self.patches.len() {
                return bad(format!("names patch {}, but there are {}", t.patch, self.patches.len()));
            }
            if t.surface as usize >= self.trim_surfaces.len() {
                return bad(format!("names surface {}, but there are {}", t.surface, self.trim_surfaces.len()));
            }
            let ok = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[0] != r[1];
            if !ok(t.s) || !ok(t.t) {
                return bad("the (s, t) rectangle must be finite and not empty".into());
            }
            if std::mem::replace(&mut seen[t.patch as usize], true) {
                return bad(format!("patch {} is trimmed twice", t.patch));
            }
        }
        Ok(())
    }

    /// World-space bounds of all geometry.
    pub fn bounds(&self) -> crate::math::Aabb {
        let b = self.patches.iter().fold(crate::math::Aabb::EMPTY, |b, p| b.union(p.patch.bounds()));
        self.triangles.iter().fold(b, |b, t| b.union(t.tri.bounds()))
    }

    /// Where patch `patch` came from, if recorded.
    pub fn origin_of(&self, patch: u32) -> Option<&PatchOrigin> {
        let i = self.origins.partition_point(|o| o.patches.start <= patch).checked_sub(1)?;
        self.origins[i].patches.contains(&patch).then(|| &self.origins[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{RenderSettings, render};
    use crate::trace_scene::{GeometrySettings, TraceScene};

    /// Two triangles in slots 0 and 1 facing the camera, two materials, no slot table.
    fn two_slots() -> Scene {
        let tri = |x: f64, material| SceneTriangle {
            tri: Triangle { v: [DVec3::new(x, -1.0, 0.0), DVec3::new(x + 1.5, -1.0, 0.0), DVec3::new(x, 1.0, 0.0)] },
            normals: None,
            uv: None,
            material,
        };
        let lambert = |name: &str, c| Material { name: name.into(), bsdf: Bsdf::lambert(c), texture: None };
        Scene {
            geometry: Arc::new(Geometry { triangles: vec![tri(-1.75, 0), tri(0.25, 1)], ..Geometry::default() }),
            shading: Shading {
                materials: vec![lambert("red", DVec3::X), lambert("blue", DVec3::Z)],
                lights: vec![Light::Directional { towards: DVec3::Z, intensity: DVec3::ONE }],
                ambient: DVec3::ZERO,
                background: DVec3::ZERO,
                ..Shading::default()
            },
            camera: Some(Camera::look_at(DVec3::Z * 6.0, DVec3::ZERO, DVec3::Y, 40.0)),
        }
    }

    #[test]
    fn emission_follows_its_materials_when_scenes_are_appended_and_is_validated() {
        let mut a = two_slots();
        let mut b = two_slots();
        b.shading.emission = vec![DVec3::ZERO, DVec3::new(0.5, 1.0, 2.0)];
        a.append(b.clone());
        assert_eq!(a.shading.emission, vec![DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, DVec3::new(0.5, 1.0, 2.0)]);
        assert_eq!(a.validate(), Ok(()));
        b.shading.emission[0] = DVec3::new(-1.0, 0.0, 0.0);
        assert!(matches!(b.validate(), Err(SceneError::BadValue { .. })));
    }

    #[test]
    fn a_slot_table_reassigns_materials_on_the_same_built_geometry() {
        let mut s = two_slots();
        let ts = TraceScene::build(&s, &GeometrySettings::default());
        let cam = s.camera.expect("a camera");
        let settings = RenderSettings { width: 32, height: 16, samples_per_pixel: 1 };
        let colours = |s: &Scene| {
            let img = render(&ts, s, &cam, &settings, &|_, _| {});
            // The left and the right half of the middle row: one triangle each.
            let row = &img.pixels[8 * 32..9 * 32];
            [row[..16].iter().sum::<glam::Vec3>(), row[16..].iter().sum::<glam::Vec3>()]
        };
        let [l, r] = colours(&s);
        assert!(l.x > 0.5 && l.z == 0.0 && r.z > 0.5 && r.x == 0.0, "{l} {r}");
        // Both slots blue: the left triangle turns blue, nothing rebuilt.
        s.shading.slots = vec![1, 1];
        s.validate().expect("valid");
        let [l2, r2] = colours(&s);
        assert_eq!((l2, r2), (r, r));
        s.shading.slots = vec![1, 2];
        assert!(matches!(s.validate(), Err(SceneError::BadMaterial { what: "material slot", index: 1, .. })));
        s.shading.slots = vec![0];
        assert!(matches!(s.validate(), Err(SceneError::BadMaterial { what: "triangle", index: 1, .. })));
    }

    #[test]
    fn appending_keeps_each_scenes_slots() {
        let mut a = two_slots();
        a.shading.slots = vec![1, 0];
        let b = two_slots();
        a.append(b);
        a.validate().expect("valid");
        let names: Vec<&str> = a.triangles.iter().map(|t| a.shading.material(t.material).name.as_str()).collect();
        assert_eq!(names, ["blue", "red", "red", "blue"]);
    }
}
