//! The TOML scene file: background, ambient, camera, materials, lights and objects (model
//! files or inline planes) placed by translate/rotate/scale. Every key is optional; unknown
//! keys are errors. See the crate documentation for the format.
//!
//! One file of over 600 lines because the format's definitions (the serde structs) and the
//! builder that checks them and reports each error at its line read as one; the tests are
//! in `scene_file_tests.rs`.

use std::collections::HashMap;
use std::fmt;
use std::ops::Range;
use std::path::Path;

use glam::DVec3;
use renderer::camera::Camera;
use renderer::geometry::bezier_patch::BezierPatch;
use renderer::glam::DVec2;
use renderer::material::bsdf::{Bsdf, DEFAULT_PHONG};
use renderer::material::btf;
use renderer::material::texture::Texture;
use renderer::memory::Limit;
use renderer::scene::{Environment, Light, Material, Part, Scene, ScenePatch, SceneTriangle, Variant};
use renderer::trim::{PatchTrim, TrimLoop, TrimSegment, TrimSurface};
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use toml::Spanned;

use crate::Loaded;
use crate::bezier_text::parse_bezier_text;
use crate::envmap::load_envmap;
use crate::error::ImportError;
use crate::obj::parse_obj;
use crate::shapes::square;
use crate::texture::load_texture;
use crate::transform::Transform;

#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct SceneDef {
    background: Option<Spanned<Triple>>,
    ambient: Option<Spanned<Triple>>,
    /// The `[[variant]]` the workbench shows on opening (by name).
    active_variant: Option<Spanned<String>>,
    camera: Option<Spanned<CameraDef>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    material: Vec<MaterialDef>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    light: Vec<Spanned<LightDef>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    object: Vec<Spanned<ObjectDef>>,
    /// Replacements for materials the object files brought (after loading them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    model_material: Vec<MaterialDef>,
    environment: Option<EnvironmentDef>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    variant: Vec<VariantDef>,
    /// Cutting planes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    clip: Vec<Spanned<ClipDef>>,
    /// The workbench's edits of parts, applied on opening ([`SceneExtras::parts`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    part: Vec<Spanned<PartDef>>,
    /// How the image is shown: the scene's exposure and tone mapping.
    #[serde(skip_serializing_if = "Option::is_none")]
    view: Option<ViewDef>,
    /// Named views for a design review ([`SceneExtras::bookmarks`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    bookmark: Vec<Spanned<BookmarkDef>>,
}

/// `[[bookmark]]`: a named view, with the camera's keys (`eye`, `target`, `up`, `fov`,
/// `orthographic`).
#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct BookmarkDef {
    name: Spanned<String>,
    eye: Option<[f64; 3]>,
    target: Option<[f64; 3]>,
    up: Option<[f64; 3]>,
    fov: Option<Spanned<f64>>,
    orthographic: Option<bool>,
}

/// A named view of the scene (`[[bookmark]]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Bookmark {
    pub name: String,
    pub camera: Camera,
}

/// `[view] exposure = -1.5`, `tone = "filmic"`: how the workbench shows the image.
#[derive(Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ViewDef {
    #[serde(skip_serializing_if = "Option::is_none")]
    exposure: Option<Spanned<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tone: Option<Spanned<String>>,
}

/// The tone mappings a scene file may name.
pub const TONES: [&str; 5] = ["auto", "linear", "logarithmic", "reinhard", "filmic"];

impl ViewDef {
    pub fn new(exposure: f64, tone: &str) -> ViewDef {
        ViewDef { exposure: Some(Spanned::new(0..0, exposure)), tone: Some(Spanned::new(0..0, tone.to_owned())) }
    }
}

/// `[[clip]]`: a cutting plane; what lies on the side `normal` points to is cut away.
#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct ClipDef {
    point: [f64; 3],
    normal: [f64; 3],
}

/// `[[part]]`: how the workbench shows part `index` (in the order it lists them).
#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct PartDef {
    index: u32,
    /// The part's name, checked on opening.
    name: Option<String>,
    visible: Option<bool>,
    /// Degrees about x, then y, then z, about the part's centre; then `translate`.
    rotate: Option<[f64; 3]>,
    translate: Option<[f64; 3]>,
    /// The index of the material the whole part takes.
    material_index: Option<Spanned<u32>>,
}

/// A part's state as saved by the workbench, which applies it ([`SceneExtras`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PartEdit {
    pub index: usize,
    pub name: Option<String>,
    pub visible: bool,
    pub rotate: DVec3,
    pub translate: DVec3,
    pub material: Option<u32>,
}

/// What a scene file holds besides the scene: the workbench's edits it was saved with, and
/// its text (to save it again with new edits, [`save::scene_text`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneExtras {
    pub text: String,
    pub parts: Vec<PartEdit>,
    /// Index into the scene's variants.
    pub variant: Option<usize>,
    /// The `[environment]` map's file.
    pub environment_file: Option<std::path::PathBuf>,
    /// `[view]`: exposure in stops and a tone mapping of [`TONES`].
    pub exposure: Option<f64>,
    pub tone: Option<String>,
    /// `[[bookmark]]`s, in the file's order.
    pub bookmarks: Vec<Bookmark>,
}

/// `[[variant]] name = "red"` with `[[variant.material]]` replacements.
#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct VariantDef {
    name: Spanned<String>,
    #[serde(default)]
    material: Vec<MaterialDef>,
}

/// `[environment] file = "sky.hdr"`: an HDR lat-long map lighting the scene.
#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct EnvironmentDef {
    file: Spanned<String>,
    intensity: Option<Spanned<f64>>,
    /// Degrees about the up axis.
    rotation: Option<f64>,
    /// Directional light samples per camera sample.
    samples: Option<Spanned<u32>>,
    /// Whether the map shows behind the scene (else the `background` colour); it lights the
    /// scene either way.
    #[serde(skip_serializing_if = "Option::is_none")]
    background: Option<bool>,
}

#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct CameraDef {
    eye: Option<[f64; 3]>,
    target: Option<[f64; 3]>,
    up: Option<[f64; 3]>,
    fov: Option<Spanned<f64>>,
    /// Parallel projection (`fov` then sets the image's height at the target).
    orthographic: Option<bool>,
}

#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct MaterialDef {
    name: Spanned<String>,
    /// "phong" (the default), "car_paint", "glass", "thin_glass", "mirror", "btf" or
    /// "shadow_catcher".
    kind: Option<Spanned<String>>,
    diffuse: Option<Spanned<Triple>>,
    specular: Option<Spanned<Triple>>,
    shininess: Option<Spanned<f64>>,
    /// Car paint's flake lobe.
    flake: Option<Spanned<Triple>>,
    flake_shininess: Option<Spanned<f64>>,
    /// Refractive index of glass or of car paint's clear coat.
    ior: Option<Spanned<f64>>,
    /// Glass transmittance (per unit length when solid, once when thin); mirror reflectance.
    tint: Option<Spanned<Triple>>,
    /// `kind = "shadow_catcher"`: how much of the light the objects hide darkens the
    /// backdrop (0 to 1, default 1), and the weight of the objects' reflection in it (0 to 1,
    /// default 0, times Fresnel's).
    shadow: Option<Spanned<f64>>,
    reflection: Option<Spanned<f64>>,
    /// `kind = "btf"`: a compressed BTF file (relative to the scene) or the name of a
    /// generated micro-geometry material (leather, cloth, wood, plastic).
    btf: Option<Spanned<String>>,
    /// Texels per side of a generated BTF (default 16).
    btf_size: Option<Spanned<u32>>,
    /// BTF tiles per unit of patch (u, v) (default 4), and the texture's rotation in degrees.
    btf_scale: Option<Spanned<f64>>,
    btf_rotation: Option<f64>,
    /// nearest, quadrilinear (default) or barycentric.
    btf_scheme: Option<Spanned<String>>,
    /// A PNG or JPEG image (relative to the scene) scaling a Phong material's `diffuse` at the
    /// surface's `(u, v)`; unreadable: a warning, and the plain `diffuse`.
    texture: Option<Spanned<String>>,
    /// Repeats of the texture over `(u, v)` in `[0, 1]`: a number or `[su, sv]` (default 1).
    texture_scale: Option<Spanned<Scale2>>,
    /// The scene's default material (index 0, for objects without a `material`) under its
    /// own name.
    scene_default: Option<bool>,
    /// In `[[model_material]]` only: which material the object files brought (0: the first)
    /// this replaces the kind and parameters of.
    index: Option<Spanned<u32>>,
}

/// A number `s` (meaning `[s, s]`) or an array of 2 numbers.
#[derive(Clone, Copy, Deserialize, Serialize)]
#[serde(untagged)]
enum Scale2 {
    One(f64),
    Two([f64; 2]),
}

#[derive(Clone, Copy, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
enum LightKind {
    Directional,
    Point,
}

#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct LightDef {
    kind: Option<LightKind>,
    direction: Option<Spanned<[f64; 3]>>,
    position: Option<Spanned<[f64; 3]>>,
    intensity: Option<Spanned<Triple>>,
}

#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct ObjectDef {
    /// The part's name in the workbench (absent: the file name, or "plane" / "patches").
    name: Option<String>,
    file: Option<Spanned<String>>,
    plane: Option<PlaneDef>,
    /// Inline bicubic patches: 16 control points each, row by row.
    patches: Option<Spanned<Vec<Vec<[f64; 3]>>>>,
    trim: Option<Spanned<TrimDef>>,
    material: Option<Spanned<String>>,
    translate: Option<[f64; 3]>,
    rotate: Option<[f64; 3]>,
    scale: Option<Spanned<Triple>>,
    /// An IGES object as the paper's bicubic patches within this tolerance (relative to its
    /// diagonal), for comparison; absent: exact.
    bicubic: Option<Spanned<f64>>,
}

/// The object's patches as one trimmed surface.
#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct TrimDef {
    /// `[nu, nv]`: patch `k` covers `[k % nu, k % nu + 1] x [k / nu, k / nu + 1]` of the
    /// surface's domain. Absent: every patch covers `[0, 1]^2`.
    grid: Option<Spanned<[u32; 2]>>,
    /// Loops of segments, each segment 2 to 4 `[s, t]` control points.
    #[serde(default)]
    loops: Vec<Spanned<Vec<Vec<[f64; 2]>>>>,
    /// Circular loops `[s, t, radius]`, four cubic arcs each.
    #[serde(default)]
    circles: Vec<Spanned<[f64; 3]>>,
    /// Closed polygons through `[s, t]` points.
    #[serde(default)]
    polygons: Vec<Spanned<Vec<[f64; 2]>>>,
}

#[derive(Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct PlaneDef {
    center: Option<[f64; 3]>,
    normal: Option<Spanned<[f64; 3]>>,
    size: Option<Spanned<f64>>,
}

/// A number `s` (meaning `[s, s, s]`) or an array of 3 numbers.
#[derive(Clone, Copy)]
struct Triple(DVec3);

impl Serialize for Triple {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.to_array().serialize(s)
    }
}

impl<'de> Deserialize<'de> for Triple {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Triple;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or an array of 3 numbers")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Triple, E> {
                Ok(Triple(DVec3::splat(x)))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Triple, E> {
                Ok(Triple(DVec3::splat(x as f64)))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Triple, E> {
                Ok(Triple(DVec3::splat(x as f64)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Triple, A::Error> {
                let mut v = [0.0; 3];
                for (k, slot) in v.iter_mut().enumerate() {
                    *slot = seq.next_element()?.ok_or_else(|| de::Error::invalid_length(k, &"3 numbers"))?;
                }
                if seq.next_element::<f64>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &"3 numbers"));
                }
                Ok(Triple(DVec3::from_array(v)))
            }
        }
        d.deserialize_any(V)
    }
}

/// Reads a scene file's `text`; `file` names it and is where object files are looked up from.
pub fn parse_scene(text: &str, file: &Path) -> Result<Loaded, ImportError> {
    parse_scene_with(text, file, &crate::LoadOptions::default())
}

/// [`parse_scene`], its IGES objects loaded with `opts` (tolerance, conversion, model cache)
/// unless an object asks for `bicubic = TOL`.
pub fn parse_scene_with(text: &str, file: &Path, opts: &crate::LoadOptions) -> Result<Loaded, ImportError> {
    let def: SceneDef = toml::from_str(text).map_err(|e| match e.span() {
        Some(s) => ImportError::at(file, line_at(text, s.start), e.message().trim()),
        None => ImportError::in_file(file, e.message().trim()),
    })?;
    let b = Builder {
        text,
        file,
        dir: file.parent().unwrap_or(Path::new("")),
        notes: Default::default(),
        models: Default::default(),
        opts,
    };
    let mut scene = Scene::default();
    let mut warnings = Vec::new();
    if let Some(c) = &def.background {
        scene.shading.background = b.color(c, "background")?;
    }
    if let Some(c) = &def.ambient {
        scene.shading.ambient = b.color(c, "ambient")?;
    }
    let names = b.materials(&def.material, &mut scene.shading.materials)?;
    let own_materials = scene.shading.materials.len();
    b.btfs(&def.material, &names, &mut scene)?;
    for l in &def.light {
        scene.shading.lights.push(b.light(l)?);
    }
    // The scene grows object by object: stop at the first that takes it over the memory limit.
    let limit = Limit::current().map_err(|e| ImportError::in_file(file, e.to_string()))?;
    let mut bytes = 0;
    for (k, o) in def.object.iter().enumerate() {
        let (patches, triangles) = (scene.patches.len(), scene.triangles.len());
        opts.progress.outer(format!("object {} of {}", k + 1, def.object.len()));
        b.object(o, &names, &mut scene, &mut warnings)?;
        bytes += scene.patches[patches..].iter().map(|p| p.patch.memory_bytes() as u64 + 4).sum::<u64>()
            + (scene.triangles.len() - triangles) as u64 * std::mem::size_of::<SceneTriangle>() as u64;
        if let Some(l) = &limit {
            l.check(bytes, || {
                format!(
                    "the scene up to this object ({} patches, {} triangles)",
                    scene.patches.len(),
                    scene.triangles.len()
                )
            })
            .map_err(|e| b.err(o.span(), e.0))?;
        }
    }
    opts.progress.outer("");
    for d in &def.model_material {
        b.model_material(d, own_materials, &mut scene.shading.materials)?;
    }
    for v in &def.variant {
        scene.shading.variants.push(b.variant(v, &names)?);
    }
    let mut extras = SceneExtras { text: text.to_owned(), ..SceneExtras::default() };
    if let Some(e) = &def.environment {
        scene.shading.environment = Some(b.environment(e, &mut warnings)?);
        extras.environment_file = Some(b.dir.join(e.file.get_ref()));
    }
    for c in &def.clip {
        let (point, normal) = (DVec3::from(c.get_ref().point), DVec3::from(c.get_ref().normal));
        if !(point.is_finite() && normal.is_finite() && normal.length() > 0.0) {
            return Err(b.err(c.span(), "a `[[clip]]` needs a finite `point` and a finite non-zero `normal`"));
        }
        scene.shading.clip_planes.push(renderer::scene::ClipPlane { point, normal });
    }
    for p in &def.part {
        extras.parts.push(b.part(p, scene.shading.materials.len())?);
    }
    if let Some(v) = &def.view {
        if let Some(e) = &v.exposure {
            if !(e.get_ref().is_finite() && e.get_ref().abs() <= 20.0) {
                return Err(b.err(e.span(), format!("`exposure` must be -20 to 20 stops, found {}", e.get_ref())));
            }
            extras.exposure = Some(*e.get_ref());
        }
        if let Some(t) = &v.tone {
            if !TONES.contains(&t.get_ref().as_str()) {
                return Err(
                    b.err(t.span(), format!("`tone` must be one of {}, found `{}`", TONES.join(", "), t.get_ref()))
                );
            }
            extras.tone = Some(t.get_ref().clone());
        }
    }
    if let Some(v) = &def.active_variant {
        let found = scene.shading.variants.iter().position(|x| x.name == *v.get_ref());
        extras.variant =
            Some(found.ok_or_else(|| b.err(v.span(), format!("no `[[variant]]` is named `{}`", v.get_ref())))?);
    }
    scene.validate().map_err(|e| ImportError::in_file(file, e.to_string()))?;
    if let Some(c) = &def.camera {
        scene.camera = Some(b.camera(c, &scene)?);
    }
    for m in &def.bookmark {
        let d = m.get_ref();
        let name = d.name.get_ref().trim();
        if name.is_empty() {
            return Err(b.err(d.name.span(), "a bookmark needs a non-empty `name`"));
        }
        if extras.bookmarks.iter().any(|x: &Bookmark| x.name == name) {
            return Err(b.err(d.name.span(), format!("two bookmarks are named `{name}`")));
        }
        let (eye, target, up, fov, orthographic) = (d.eye, d.target, d.up, d.fov.clone(), d.orthographic);
        let c = Spanned::new(m.span(), CameraDef { eye, target, up, fov, orthographic });
        extras.bookmarks.push(Bookmark { name: name.to_owned(), camera: b.camera(&c, &scene)? });
    }
    warnings.extend(b.notes.take());
    Ok(Loaded { scene, warnings, report: None, scene_file: Some(extras) })
}

/// The scene material index each `[[material]]` takes (0: the default, `scene_default` or
/// named "default"); `None` for a name defined twice or a second default.
fn material_slots(defs: &[MaterialDef]) -> Vec<Option<u32>> {
    let mut names = std::collections::HashSet::new();
    let (mut default_given, mut next) = (false, 1);
    defs.iter()
        .map(|d| {
            let name = d.name.get_ref();
            if !names.insert(name.as_str()) {
                return None;
            }
            if d.scene_default == Some(true) || name == "default" {
                return (!std::mem::replace(&mut default_given, true)).then_some(0);
            }
            next += 1;
            Some(next - 1)
        })
        .collect()
}

/// The 1-based line holding byte `offset` of `text`.
fn line_at(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end].iter().filter(|&&c| c == b'\n').count() + 1
}

struct Builder<'a> {
    text: &'a str,
    file: &'a Path,
    dir: &'a Path,
    /// Warnings from where no list is at hand (unreadable textures).
    notes: std::cell::RefCell<Vec<String>>,
    /// Object files read so far, by path and import options.
    models: std::cell::RefCell<HashMap<String, std::rc::Rc<ObjectModel>>>,
    /// How IGES objects are loaded.
    opts: &'a crate::LoadOptions,
}

/// An object file as read, before its placement.
enum ObjectModel {
    /// IGES or a converted model: trimmed surfaces, parts and origins.
    Cad(Box<Scene>),
    Mesh(crate::obj::ObjMesh),
    Patches(Vec<BezierPatch>),
}

impl Builder<'_> {
    fn err(&self, span: Range<usize>, message: impl Into<String>) -> ImportError {
        ImportError::at(self.file, line_at(self.text, span.start), message)
    }

    fn color(&self, c: &Spanned<Triple>, what: &str) -> Result<DVec3, ImportError> {
        let v = c.get_ref().0;
        if !(v.is_finite() && v.min_element() >= 0.0) {
            return Err(self.err(c.span(), format!("`{what}` must be finite and not negative, found {v}")));
        }
        Ok(v)
    }

    /// The scattering function a material names with `kind` (Phong without one); a BTF's is
    /// set by `btfs`, once the BTFs are loaded.
    fn bsdf(&self, d: &MaterialDef, phong: Bsdf) -> Result<Bsdf, ImportError> {
        let Some(kind) = &d.kind else { return Ok(phong) };
        let diffuse = phong.diffuse();
        let num =
            |v: &Option<Spanned<f64>>, what: &str, default: f64, min: f64| -> Result<f64, ImportError> {
                match v {
                    Some(x) if !(x.get_ref().is_finite() && *x.get_ref() >= min) => Err(self
                        .err(x.span(), format!("`{what}` must be finite and at least {min}, found {}", x.get_ref()))),
                    Some(x) => Ok(*x.get_ref()),
                    None => Ok(default),
                }
            };
        let tint = |default: f64| d.tint.as_ref().map_or(Ok(DVec3::splat(default)), |c| self.color(c, "tint"));
        let ior = num(&d.ior, "ior", 1.5, 1.0)?;
        Ok(match kind.get_ref().as_str() {
            "phong" | "btf" => phong,
            "car_paint" => Bsdf::CarPaint {
                base: diffuse,
                flake: d.flake.as_ref().map_or(Ok(DVec3::splat(0.2)), |c| self.color(c, "flake"))?,
                flake_shininess: num(&d.flake_shininess, "flake_shininess", 60.0, 0.0)?,
                coat_ior: ior,
            },
            "glass" => Bsdf::Glass { ior, tint: tint(1.0)?, thin: false },
            "thin_glass" => Bsdf::Glass { ior, tint: tint(1.0)?, thin: true },
            "mirror" => Bsdf::Mirror { tint: tint(0.9)? },
            "shadow_catcher" => {
                let unit = |v: &Option<Spanned<f64>>, what: &str, default: f64| match v {
                    Some(x) if !(0.0..=1.0).contains(x.get_ref()) => {
                        Err(self.err(x.span(), format!("`{what}` must be between 0 and 1, found {}", x.get_ref())))
                    }
                    Some(x) => Ok(*x.get_ref()),
                    None => Ok(default),
                };
                Bsdf::ShadowCatcher {
                    shadow: unit(&d.shadow, "shadow", 1.0)?,
                    reflection: unit(&d.reflection, "reflection", 0.0)?,
                }
            }
            other => {
                return Err(self.err(
                    kind.span(),
                    format!(
                        "unknown material kind `{other}`; the kinds are phong, car_paint, glass, thin_glass, mirror, btf, shadow_catcher"
                    ),
                ));
            }
        })
    }

    /// The `[environment]` map, loaded relative to the scene file.
    fn environment(&self, e: &EnvironmentDef, warnings: &mut Vec<String>) -> Result<Environment, ImportError> {
        let path = self.dir.join(e.file.get_ref());
        let (mut map, w) = load_envmap(&path)?;
        warnings.extend(w);
        if let Some(i) = &e.intensity {
            // Finite in the precision the map is scaled in (f32).
            if !((*i.get_ref() as f32).is_finite() && *i.get_ref() >= 0.0) {
                return Err(self.err(
                    i.span(),
                    format!("`intensity` must be finite (below 3.4e38) and not negative, found {}", i.get_ref()),
                ));
            }
            map.intensity = *i.get_ref() as f32;
        }
        let rotation = e.rotation.unwrap_or(0.0);
        if !rotation.is_finite() {
            return Err(
                self.err(e.file.span(), format!("the environment's `rotation` must be finite, found {rotation}"))
            );
        }
        map.rotation = rotation.to_radians();
        let samples = match &e.samples {
            Some(s) if *s.get_ref() == 0 || *s.get_ref() > 4096 => {
                return Err(self.err(s.span(), format!("`samples` must be 1 to 4096, found {}", s.get_ref())));
            }
            Some(s) => *s.get_ref(),
            None => 16,
        };
        Ok(Environment { visible: e.background.unwrap_or(true), ..Environment::new(map, samples) })
    }

    fn nonzero(&self, v: &Spanned<[f64; 3]>, what: &str) -> Result<DVec3, ImportError> {
        let d = DVec3::from_array(*v.get_ref());
        if !(d.is_finite() && d.length() > 0.0) {
            return Err(self.err(v.span(), format!("`{what}` must be a finite vector of non-zero length, found {d}")));
        }
        Ok(d)
    }

    /// Loads or generates the BTF of each `kind = "btf"` material (each file or generated
    /// material once) and gives the material its `Bsdf::Btf`.
    fn btfs(&self, defs: &[MaterialDef], names: &HashMap<String, u32>, scene: &mut Scene) -> Result<(), ImportError> {
        let mut loaded: HashMap<(String, u32), u32> = HashMap::new();
        let is_btf = |d: &&MaterialDef| d.kind.as_ref().is_some_and(|k| k.get_ref() == "btf");
        let count = defs.iter().filter(is_btf).count();
        for (k, d) in defs.iter().filter(is_btf).enumerate() {
            let progress = &self.opts.progress;
            progress.stage(format!("BTF materials: `{}`", d.name.get_ref()), count);
            progress.step(k);
            let source = d.btf.as_ref().ok_or_else(|| {
                self.err(d.name.span(), "a `btf` material needs `btf = \"FILE.btf\"` or a generated material name (leather, cloth, wood, plastic)")
            })?;
            let size = match &d.btf_size {
                Some(s) if !(1..=64).contains(s.get_ref()) => {
                    return Err(self.err(s.span(), format!("`btf_size` must be 1 to 64 texels, found {}", s.get_ref())));
                }
                Some(s) => *s.get_ref(),
                None => 16,
            };
            let key = (source.get_ref().clone(), size);
            let index = match loaded.get(&key) {
                Some(&i) => i,
                None => {
                    let btf = match btf::MaterialKind::parse(source.get_ref()) {
                        Some(kind) => {
                            let dir = crate::cache::default_dir();
                            let settings = btf::CompressSettings::default();
                            let mut notes = self.notes.borrow_mut();
                            crate::cache::generated_btf(dir.as_deref(), kind, size as usize, &settings, &mut notes)
                        }
                        None => {
                            let path = self.dir.join(source.get_ref());
                            btf::file::read(&path).map_err(|e| self.err(source.span(), e.to_string()))?
                        }
                    };
                    scene.shading.btfs.push(std::sync::Arc::new(btf));
                    let i = scene.shading.btfs.len() as u32 - 1;
                    loaded.insert(key, i);
                    i
                }
            };
            let scale = match &d.btf_scale {
                Some(s) if !(s.get_ref().is_finite() && *s.get_ref() > 0.0) => {
                    return Err(
                        self.err(s.span(), format!("`btf_scale` must be finite and positive, found {}", s.get_ref()))
                    );
                }
                Some(s) => *s.get_ref(),
                None => 4.0,
            };
            let scheme = match &d.btf_scheme {
                Some(s) => btf::Scheme::parse(s.get_ref()).ok_or_else(|| {
                    self.err(
                        s.span(),
                        format!("unknown `btf_scheme` `{}`; use nearest, quadrilinear or barycentric", s.get_ref()),
                    )
                })?,
                None => btf::Scheme::Quadrilinear,
            };
            let rotation = d.btf_rotation.unwrap_or(0.0).to_radians();
            if !rotation.is_finite() {
                return Err(self.err(d.name.span(), "`btf_rotation` must be finite"));
            }
            let m = names.get(d.name.get_ref()).copied().unwrap_or(0) as usize;
            let mapping = btf::surface::BtfMapping { scale, rotation, scheme };
            scene.shading.materials[m].bsdf = Bsdf::Btf { btf: index, mapping };
        }
        Ok(())
    }

    /// Fills `materials` (index 0 is the scene default, replaced by a material named
    /// "default") and returns the index of each name.
    fn materials(
        &self,
        defs: &[MaterialDef],
        materials: &mut Vec<Material>,
    ) -> Result<HashMap<String, u32>, ImportError> {
        let mut names = HashMap::from([("default".to_owned(), 0u32)]);
        for (d, slot) in defs.iter().zip(material_slots(defs)) {
            let name = d.name.get_ref();
            if let Some(i) = &d.index {
                return Err(self.err(i.span(), "`index` is for `[[model_material]]` only"));
            }
            let m = self.material(d)?;
            match slot {
                Some(0) => materials[0] = m,
                Some(_) => materials.push(m),
                None => {
                    return Err(
                        self.err(d.name.span(), format!("material `{name}` is defined twice, or a second default"))
                    );
                }
            }
            names.insert(name.clone(), slot.unwrap_or(0));
        }
        Ok(names)
    }

    /// `[[model_material]]`: new kind and parameters for material `index` of those the object
    /// files brought (after the scene's `own` materials); its texture stays.
    fn model_material(&self, d: &MaterialDef, own: usize, materials: &mut [Material]) -> Result<(), ImportError> {
        let i = d.index.as_ref().ok_or_else(|| self.err(d.name.span(), "a `[[model_material]]` needs `index`"))?;
        let brought = materials.len() - own;
        let m = materials.get_mut(own + *i.get_ref() as usize).ok_or_else(|| {
            self.err(i.span(), format!("`index` {}: the object files brought {brought} materials", i.get_ref()))
        })?;
        if d.kind.as_ref().is_some_and(|k| k.get_ref() == "btf") || d.texture.is_some() || d.scene_default.is_some() {
            return Err(self.err(d.name.span(), "a `[[model_material]]` takes no BTF, texture or `scene_default`"));
        }
        m.bsdf = self.material(d)?.bsdf;
        Ok(())
    }

    /// A `[[part]]` edit; `materials`: how many the scene has.
    fn part(&self, p: &Spanned<PartDef>, materials: usize) -> Result<PartEdit, ImportError> {
        let d = p.get_ref();
        let (rotate, translate) =
            (DVec3::from(d.rotate.unwrap_or_default()), DVec3::from(d.translate.unwrap_or_default()));
        if !(rotate.is_finite() && translate.is_finite()) {
            return Err(self.err(p.span(), "a part's `rotate` and `translate` must be finite"));
        }
        let material = match &d.material_index {
            Some(m) if *m.get_ref() as usize >= materials => {
                return Err(self
                    .err(m.span(), format!("`material_index` {}: the scene has {materials} materials", m.get_ref())));
            }
            m => m.as_ref().map(|m| *m.get_ref()),
        };
        Ok(PartEdit {
            index: d.index as usize,
            name: d.name.clone(),
            visible: d.visible.unwrap_or(true),
            rotate,
            translate,
            material,
        })
    }

    fn material(&self, d: &MaterialDef) -> Result<Material, ImportError> {
        let name = d.name.get_ref();
        if name.is_empty() {
            return Err(self.err(d.name.span(), "a material needs a non-empty `name`"));
        }
        let (diffuse, specular, shininess) = DEFAULT_PHONG;
        let shininess = match &d.shininess {
            Some(s) if !(s.get_ref().is_finite() && *s.get_ref() >= 0.0) => {
                return Err(
                    self.err(s.span(), format!("`shininess` must be finite and not negative, found {}", s.get_ref()))
                );
            }
            Some(s) => *s.get_ref(),
            None => shininess,
        };
        let phong = Bsdf::Phong {
            diffuse: d.diffuse.as_ref().map_or(Ok(diffuse), |c| self.color(c, "diffuse"))?,
            specular: d.specular.as_ref().map_or(Ok(specular), |c| self.color(c, "specular"))?,
            shininess,
        };
        let bsdf = self.bsdf(d, phong)?;
        let btf = d.kind.as_ref().is_some_and(|k| k.get_ref() == "btf");
        Ok(Material { name: name.clone(), texture: self.texture(d, bsdf.has_diffuse() && !btf)?, bsdf })
    }

    /// A material's `texture`: an error for a kind without a diffuse colour or a bad scale; a file that cannot
    /// be read is a warning naming it, and the material keeps its plain `diffuse` colour.
    fn texture(&self, d: &MaterialDef, has_diffuse: bool) -> Result<Option<Texture>, ImportError> {
        let Some(f) = &d.texture else {
            return match &d.texture_scale {
                Some(s) => Err(self.err(s.span(), "`texture_scale` needs a `texture`")),
                None => Ok(None),
            };
        };
        if !has_diffuse {
            return Err(
                self.err(f.span(), "`texture` scales a diffuse colour: it is for `phong` and `car_paint` materials")
            );
        }
        let scale = match d.texture_scale.as_ref().map(|s| (s.span(), *s.get_ref())) {
            None => DVec2::ONE,
            Some((span, s)) => {
                let v = match s {
                    Scale2::One(x) => DVec2::splat(x),
                    Scale2::Two(v) => DVec2::from_array(v),
                };
                if !(v.is_finite() && v.min_element() > 0.0) {
                    return Err(self.err(span, format!("`texture_scale` must be positive and finite, found {v}")));
                }
                v
            }
        };
        match load_texture(&self.dir.join(f.get_ref()), scale) {
            Ok(t) => Ok(Some(t)),
            Err(e) => {
                let line = line_at(self.text, f.span().start);
                let name = d.name.get_ref();
                let msg = format!("{}:{line}: {e}; material `{name}` uses its `diffuse` colour", self.file.display());
                self.notes.borrow_mut().push(msg);
                Ok(None)
            }
        }
    }

    /// `[[variant]]`: a name and `[[variant.material]]` entries, each replacing the scene's
    /// material of the same name.
    fn variant(&self, v: &VariantDef, names: &HashMap<String, u32>) -> Result<Variant, ImportError> {
        if v.name.get_ref().is_empty() {
            return Err(self.err(v.name.span(), "a variant needs a non-empty `name`"));
        }
        let mut materials = Vec::new();
        for d in &v.material {
            if d.index.is_some() || d.scene_default.is_some() {
                return Err(self.err(d.name.span(), "a variant's material takes no `index` or `scene_default`"));
            }
            let Some(&i) = names.get(d.name.get_ref()) else {
                let msg = format!(
                    "variant `{}` replaces material `{}`, which the scene does not define",
                    v.name.get_ref(),
                    d.name.get_ref()
                );
                return Err(self.err(d.name.span(), msg));
            };
            materials.push((i, self.material(d)?));
        }
        Ok(Variant { name: v.name.get_ref().clone(), materials })
    }

    fn light(&self, l: &Spanned<LightDef>) -> Result<Light, ImportError> {
        let d = l.get_ref();
        let kind = match (d.kind, &d.direction, &d.position) {
            (Some(k), _, _) => k,
            (None, Some(_), None) => LightKind::Directional,
            (None, None, Some(_)) => LightKind::Point,
            _ => {
                return Err(self.err(
                    l.span(),
                    "a light needs `kind`, or one of `direction` (directional) and `position` (point)",
                ));
            }
        };
        let intensity = d.intensity.as_ref().map_or(Ok(DVec3::ONE), |c| self.color(c, "intensity"))?;
        match kind {
            LightKind::Directional => {
                if let Some(p) = &d.position {
                    return Err(
                        self.err(p.span(), "`position` is for point lights; a directional light has `direction`")
                    );
                }
                let dir = d
                    .direction
                    .as_ref()
                    .ok_or_else(|| self.err(l.span(), "a directional light needs `direction` (towards the light)"))?;
                // A unit direction (to rounding: as saved) is kept as it is.
                let d = self.nonzero(dir, "direction")?;
                let towards = if (d.length_squared() - 1.0).abs() <= 4.0 * f64::EPSILON { d } else { d.normalize() };
                Ok(Light::Directional { towards, intensity })
            }
            LightKind::Point => {
                if let Some(p) = &d.direction {
                    return Err(
                        self.err(p.span(), "`direction` is for directional lights; a point light has `position`")
                    );
                }
                let p = d.position.as_ref().ok_or_else(|| self.err(l.span(), "a point light needs `position`"))?;
                let position = DVec3::from_array(*p.get_ref());
                if !position.is_finite() {
                    return Err(self.err(p.span(), "`position` must be finite"));
                }
                Ok(Light::Point { position, intensity })
            }
        }
    }

    fn object(
        &self,
        o: &Spanned<ObjectDef>,
        names: &HashMap<String, u32>,
        scene: &mut Scene,
        warnings: &mut Vec<String>,
    ) -> Result<(), ImportError> {
        let d = o.get_ref();
        let scale = match &d.scale {
            Some(s) if s.get_ref().0.abs().min_element() == 0.0 => {
                return Err(self.err(s.span(), "`scale` must not be zero"));
            }
            Some(s) => s.get_ref().0,
            None => DVec3::ONE,
        };
        let xf = Transform::new(
            d.translate.map_or(DVec3::ZERO, DVec3::from),
            d.rotate.map_or(DVec3::ZERO, DVec3::from),
            scale,
        )
        .ok_or_else(|| self.err(o.span(), "`translate`, `rotate` and `scale` must be finite"))?;
        let material = match &d.material {
            Some(n) => Some(*names.get(n.get_ref()).ok_or_else(|| {
                let mut known: Vec<&str> = names.keys().map(String::as_str).collect();
                known.sort_unstable();
                self.err(
                    n.span(),
                    format!("unknown material `{}`; the scene defines {}", n.get_ref(), known.join(", ")),
                )
            })?),
            None => None,
        };
        let (first_patch, first_triangle, parts) = (scene.patches.len(), scene.triangles.len(), scene.parts.len());
        let conversion = match &d.bicubic {
            Some(t) if !(t.get_ref().is_finite() && *t.get_ref() > 0.0) => {
                return Err(
                    self.err(t.span(), format!("`bicubic` must be a positive tolerance, found {}", t.get_ref()))
                );
            }
            Some(t) => crate::LoadOptions {
                tolerance: *t.get_ref(),
                conversion: crate::iges::Conversion::Bicubic,
                ..self.opts.clone()
            },
            None => self.opts.clone(),
        };
        let iges_file = d.file.as_ref().is_some_and(|f| {
            let f = f.get_ref().to_ascii_lowercase();
            f.ends_with(".igs") || f.ends_with(".iges")
        });
        if let (Some(t), false) = (&d.bicubic, iges_file) {
            return Err(self.err(t.span(), "`bicubic` applies to IGES objects only"));
        }
        let placed = match (&d.file, &d.plane, &d.patches) {
            (Some(f), None, None) => self.model(f, material, &xf, &conversion, scene, warnings),
            (None, None, Some(ps)) => {
                for (k, cps) in ps.get_ref().iter().enumerate() {
                    let cp: [DVec3; 16] =
                        cps.iter().map(|c| DVec3::from_array(*c)).collect::<Vec<_>>().try_into().map_err(
                            |v: Vec<DVec3>| {
                                self.err(ps.span(), format!("inline patch {k} has {} control points, not 16", v.len()))
                            },
                        )?;
                    let patch = BezierPatch::new(cp);
                    scene
                        .geometry_mut()
                        .patches
                        .push(ScenePatch { patch: xf.patch(&patch.into()), material: material.unwrap_or(0) });
                }
                Ok(())
            }
            (None, Some(p), None) => {
                let normal = p.normal.as_ref().map_or(Ok(DVec3::Y), |n| self.nonzero(n, "normal"))?;
                let size = match &p.size {
                    Some(s) if !(s.get_ref().is_finite() && *s.get_ref() > 0.0) => {
                        return Err(self.err(s.span(), format!("`size` must be positive, found {}", s.get_ref())));
                    }
                    Some(s) => *s.get_ref(),
                    None => 10.0,
                };
                let center = p.center.map_or(DVec3::ZERO, DVec3::from);
                let quad = square(center, normal, size, material.unwrap_or(0));
                scene.geometry_mut().triangles.extend(quad.iter().map(|t| xf.triangle(t)));
                Ok(())
            }
            _ => Err(self.err(o.span(), "an object needs exactly one of `file`, `plane` and `patches`")),
        };
        placed?;
        // One part per object, unless its model brought its own (IGES groups, STEP products):
        // then the object's `name` names its one part, or heads the names of its several.
        if let (Some(name), true) = (&d.name, scene.parts.len() > parts) {
            let brought = &mut scene.geometry_mut().parts[parts..];
            if let [one] = brought {
                one.name = name.clone();
            } else {
                for p in brought {
                    p.name = format!("{name} / {}", p.name);
                }
            }
        }
        if scene.parts.len() == parts {
            let kind = if d.plane.is_some() { "plane" } else { "patches" };
            let file = d.file.as_ref().map(|f| f.get_ref().rsplit(['/', '\\']).next().unwrap_or(kind).to_owned());
            let (patches, triangles) = (scene.patches.len() as u32, scene.triangles.len() as u32);
            scene.geometry_mut().parts.push(Part {
                name: d.name.clone().or(file).unwrap_or_else(|| kind.to_owned()),
                patches: std::iter::once(first_patch as u32..patches).collect(),
                triangles: std::iter::once(first_triangle as u32..triangles).collect(),
            });
        }
        if let Some(t) = &d.trim {
            let mirrored = scale.x * scale.y * scale.z < 0.0;
            self.trim(t, first_patch..scene.patches.len(), mirrored, scene, warnings)?;
        }
        Ok(())
    }

    /// The object's patches (`range`) become one trimmed surface.
    fn trim(
        &self,
        t: &Spanned<TrimDef>,
        range: Range<usize>,
        mirrored: bool,
        scene: &mut Scene,
        warnings: &mut Vec<String>,
    ) -> Result<(), ImportError> {
        let d = t.get_ref();
        if range.is_empty() {
            return Err(self.err(t.span(), "`trim` needs an object with patches (a patch file or `patches`)"));
        }
        let finite = |p: &[f64; 2]| p.iter().all(|x| x.is_finite());
        let mut surf = TrimSurface::default();
        for l in &d.loops {
            let mut segments = Vec::new();
            for (k, seg) in l.get_ref().iter().enumerate() {
                if !seg.iter().all(finite) {
                    return Err(self.err(l.span(), format!("trim loop segment {k} has a NaN or infinite point")));
                }
                let pts: Vec<DVec2> = seg.iter().map(|p| DVec2::from_array(*p)).collect();
                segments.push(TrimSegment::from_points(&pts).ok_or_else(|| {
                    self.err(l.span(), format!("trim loop segment {k} has {} points; a segment has 2 to 4", pts.len()))
                })?);
            }
            if segments.is_empty() {
                return Err(self.err(l.span(), "a trim loop needs at least one segment"));
            }
            surf.loops.push(TrimLoop { segments });
        }
        for c in &d.circles {
            let [x, y, r] = *c.get_ref();
            if !(x.is_finite() && y.is_finite() && r.is_finite() && r > 0.0) {
                return Err(self.err(c.span(), "a trim circle is `[s, t, radius]` with a finite positive radius"));
            }
            surf.loops.push(TrimLoop::circle(DVec2::new(x, y), r));
        }
        for p in &d.polygons {
            if p.get_ref().len() < 3 || !p.get_ref().iter().all(finite) {
                return Err(self.err(p.span(), "a trim polygon needs at least 3 finite `[s, t]` points"));
            }
            let pts: Vec<DVec2> = p.get_ref().iter().map(|q| DVec2::from_array(*q)).collect();
            surf.loops.push(TrimLoop::polygon(&pts));
        }
        if surf.loops.is_empty() {
            return Err(self.err(t.span(), "`trim` needs at least one of `loops`, `circles` and `polygons`"));
        }
        let (_, notes) = renderer::trim::repair::repair(&surf);
        let line = line_at(self.text, t.span().start);
        warnings.extend(notes.into_iter().map(|n| format!("{}:{line}: {n}", self.file.display())));
        let n = range.len();
        let grid = match &d.grid {
            Some(g) => {
                let [nu, nv] = *g.get_ref();
                if nu == 0 || nv == 0 || (nu as usize) * (nv as usize) != n {
                    return Err(
                        self.err(g.span(), format!("`grid = [{nu}, {nv}]` does not match the object's {n} patches"))
                    );
                }
                Some(nu as usize)
            }
            None => None,
        };
        let surface = scene.trim_surfaces.len() as u32;
        scene.geometry_mut().trim_surfaces.push(surf);
        for (k, patch) in range.enumerate() {
            let (i, j) = grid.map_or((0.0, 0.0), |nu| ((k % nu) as f64, (k / nu) as f64));
            // A mirroring transform reverses each patch's rows, so `u` runs backwards.
            let s = if mirrored { [i + 1.0, i] } else { [i, i + 1.0] };
            scene.geometry_mut().patch_trims.push(PatchTrim {
                patch: patch as u32,
                surface,
                s,
                t: [j, j + 1.0],
                angular: [false; 2],
            });
        }
        Ok(())
    }

    /// An object file, relative to the scene file: `.obj`, `.igs`/`.iges` or Bézier patch text.
    fn model(
        &self,
        f: &Spanned<String>,
        material: Option<u32>,
        xf: &Transform,
        iges: &crate::LoadOptions,
        scene: &mut Scene,
        warnings: &mut Vec<String>,
    ) -> Result<(), ImportError> {
        let name = f.get_ref();
        let path = self.dir.join(name);
        let kind = crate::FileKind::of(&path);
        if kind.is_cad() && xf.mirrors() {
            // Trimmed CAD surfaces (IGES, or converted to .ffmodel): their trims map each
            // patch's (u, v) onto the surface's (s, t), which a mirroring transform (reversing u)
            // would break.
            return Err(self.err(f.span(), format!("object file `{name}`: IGES models cannot take a mirroring scale")));
        }
        // A file placed many times is read once (and warns once).
        let key = format!("{}\0{iges:?}", path.display());
        let cached = self.models.borrow().get(&key).cloned();
        let model = match cached {
            Some(m) => {
                self.opts.progress.stage(format!("placing {} again", crate::progress::file_name(&path)), 0);
                m
            }
            None => {
                if !kind.is_cad() {
                    self.opts.progress.stage(format!("reading {}", crate::progress::file_name(&path)), 0);
                }
                let m = std::rc::Rc::new(self.read_model(f, &path, kind, iges, warnings)?);
                self.models.borrow_mut().insert(key, m.clone());
                m
            }
        };
        match &*model {
            ObjectModel::Cad(model) => {
                let mut model = (**model).clone();
                if material.is_some() {
                    // The object's material replaces the model's own: listed, they would show
                    // (three "default"s) and be saved, but shade nothing.
                    let sh = &mut model.shading;
                    (sh.materials, sh.slots, sh.variants) = (Vec::new(), Vec::new(), Vec::new());
                }
                for p in model.geometry_mut().patches.iter_mut() {
                    p.patch = xf.patch(&p.patch);
                }
                let first = scene.patches.len();
                scene.append(model);
                if let Some(m) = material {
                    scene.geometry_mut().patches[first..].iter_mut().for_each(|p| p.material = m);
                }
            }
            ObjectModel::Mesh(mesh) => {
                let base = scene.shading.materials.len() as u32;
                if material.is_none() {
                    scene.shading.materials.extend(mesh.materials.iter().cloned());
                }
                scene.geometry_mut().triangles.extend(mesh.triangles.iter().map(|t| {
                    let mut t = xf.triangle(t);
                    t.material = material.unwrap_or(base + t.material);
                    t
                }));
            }
            ObjectModel::Patches(patches) => {
                let material = material.unwrap_or(0);
                scene
                    .geometry_mut()
                    .patches
                    .extend(patches.iter().map(|p| ScenePatch { patch: xf.patch(&(*p).into()), material }));
            }
        }
        Ok(())
    }

    /// The object file at `path`, as read (untransformed); its warnings go to `warnings`.
    fn read_model(
        &self,
        f: &Spanned<String>,
        path: &Path,
        kind: crate::FileKind,
        iges: &crate::LoadOptions,
        warnings: &mut Vec<String>,
    ) -> Result<ObjectModel, ImportError> {
        let name = f.get_ref();
        match kind {
            crate::FileKind::Scene => {
                return Err(
                    self.err(f.span(), format!("object file `{name}` is a scene file; scenes cannot include scenes"))
                );
            }
            k if k.is_environment() => {
                return Err(self.err(
                    f.span(),
                    format!("object file `{name}` is an environment map; give it as `environment` instead"),
                ));
            }
            _ => {}
        }
        if let Err(e) = std::fs::metadata(path) {
            return Err(self.err(f.span(), format!("cannot read object file `{name}` ({}): {e}", path.display())));
        }
        if kind.is_cad() {
            // Through the caller's options and model cache; a converted model
            // (`freeform import --out`) is the IGES file's scene as it was.
            let l = crate::load_with(path, iges)?;
            warnings.extend(l.warnings);
            return Ok(ObjectModel::Cad(Box::new(l.scene)));
        }
        let text = crate::error::read_text(path)?;
        if kind == crate::FileKind::Mesh {
            let mut mesh = parse_obj(&text, path)?;
            warnings.append(&mut mesh.warnings);
            Ok(ObjectModel::Mesh(mesh))
        } else {
            let (patches, w) = parse_bezier_text(&text, path)?;
            warnings.extend(w);
            Ok(ObjectModel::Patches(patches))
        }
    }

    /// The camera; a missing `target` or `eye` comes from framing the geometry as the
    /// renderer would.
    fn camera(&self, c: &Spanned<CameraDef>, scene: &Scene) -> Result<Camera, ImportError> {
        let d = c.get_ref();
        let fov = match &d.fov {
            Some(f) if !(*f.get_ref() > 0.0 && *f.get_ref() < 180.0) => {
                return Err(
                    self.err(f.span(), format!("`fov` must be between 0 and 180 degrees, found {}", f.get_ref()))
                );
            }
            Some(f) => *f.get_ref(),
            None => 35.0,
        };
        let up = d.up.map_or(DVec3::Y, DVec3::from);
        let framed = Camera::framing(&scene.bounds(), DVec3::new(1.0, 0.8, 1.6), up, fov);
        let target = d.target.map_or(framed.target, DVec3::from);
        let eye = d.eye.map_or(target + (framed.eye - framed.target), DVec3::from);
        let view = target - eye;
        if !(eye.is_finite() && target.is_finite() && view.length() > 0.0) {
            return Err(self.err(c.span(), "the camera's `eye` and `target` must be finite and distinct"));
        }
        if !(up.is_finite() && up.cross(view).length() > 1e-9 * up.length() * view.length()) {
            return Err(
                self.err(c.span(), "the camera's `up` must be finite, non-zero and not along the view direction")
            );
        }
        Ok(Camera { orthographic: d.orthographic.unwrap_or(false), ..Camera::look_at(eye, target, up, fov) })
    }
}

#[path = "scene_save.rs"]
pub mod save;

#[cfg(test)]
#[path = "scene_file_tests.rs"]
mod tests;
