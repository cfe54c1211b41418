//! Writing a scene file: the scene as the workbench shows it, in the reader's own definitions
//! (serde), so that reading the file back gives the same scene. Object files, textures, BTF
//! files and the environment map are named relative to the new file.

use std::path::{Path, PathBuf};

use renderer::scene::ClipPlane;

use super::*;

/// Where the scene's geometry comes from.
#[derive(Clone, Copy, Debug)]
pub enum Source<'a> {
    /// A scene file's text ([`SceneExtras::text`]) and the file it was read from: its objects,
    /// variants and BTF sources are kept.
    Scene { text: &'a str, path: &'a Path },
    /// A model file opened on its own (IGES as bicubics within `bicubic` if given).
    Model { path: &'a Path, bicubic: Option<f64> },
    /// The built-in scene ([`crate::default_scene()`]).
    BuiltIn,
}

/// The scene to save: as loaded (`base`, from `source`) and as edited.
#[derive(Clone, Debug)]
pub struct State<'a> {
    pub source: Source<'a>,
    pub base: &'a Scene,
    /// The materials in use (the variant applied, then edited).
    pub materials: &'a [Material],
    /// Index into `base`'s variants.
    pub variant: Option<usize>,
    pub lights: &'a [Light],
    /// The environment and its map's file.
    pub environment: Option<(&'a Environment, &'a Path)>,
    pub clip_planes: &'a [ClipPlane],
    pub camera: Camera,
    /// The parts as the workbench lists them; unedited ones are left out of the file.
    pub parts: &'a [PartEdit],
    /// Exposure in stops and the tone mapping (one of [`crate::scene_file::TONES`]).
    pub view: (f64, &'a str),
    pub bookmarks: &'a [Bookmark],
}

fn sp<T>(v: T) -> Spanned<T> {
    Spanned::new(0..0, v)
}

/// The scene file's text for `st`, to be written at `to`.
pub fn scene_text(st: &State, to: &Path) -> Result<String, ImportError> {
    let dir = to.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let b = &st.base.shading;
    let mut def = match st.source {
        Source::Scene { text, path } => {
            let mut def: SceneDef = toml::from_str(text).map_err(|e| ImportError::in_file(path, e.message().trim()))?;
            let from = path.parent().unwrap_or(Path::new(""));
            for o in &mut def.object {
                if let Some(f) = &mut o.get_mut().file {
                    *f = sp(relative(&from.join(f.get_ref()), dir));
                }
            }
            for d in def.material.iter_mut().chain(def.variant.iter_mut().flat_map(|v| v.material.iter_mut())) {
                if let Some(t) = &mut d.texture {
                    *t = sp(relative(&from.join(t.get_ref()), dir));
                }
                if let Some(f) = d.btf.as_mut().filter(|f| btf::MaterialKind::parse(f.get_ref()).is_none()) {
                    *f = sp(relative(&from.join(f.get_ref()), dir));
                }
            }
            def
        }
        Source::Model { path, bicubic } => SceneDef {
            object: vec![sp(ObjectDef {
                file: Some(sp(relative(path, dir))),
                bicubic: bicubic.map(sp),
                ..blank_object()
            })],
            ..blank_scene()
        },
        Source::BuiltIn => SceneDef { object: builtin_objects(st.base)?, ..blank_scene() },
    };
    // Where the document's material `i` is in the reopened scene: an object file's materials
    // come after the scene's default.
    let offset = match st.source {
        Source::Model { path, .. } if crate::FileKind::of(path) != crate::FileKind::PatchText => 1,
        _ => 0,
    };
    let own = match st.source {
        Source::Scene { .. } => 1 + material_slots(&def.material).iter().filter(|s| s.is_some_and(|s| s > 0)).count(),
        Source::Model { .. } => 1,
        Source::BuiltIn => st.materials.len(),
    }
    .min(st.materials.len() + offset);
    // A variant of the file's own, shown: the scene keeps the materials it replaces as they
    // were loaded, the variant takes them as they are now.
    let file_variants = def.variant.len();
    let file_variant = |v: usize| v < b.variants.len() && v + file_variants >= b.variants.len();
    let active = st.variant.filter(|&v| matches!(st.source, Source::Scene { .. }) && file_variant(v));
    let replaced: Vec<u32> =
        active.map_or_else(Vec::new, |v| b.variants[v].materials.iter().map(|(i, _)| *i).collect());
    let slots = material_slots(&def.material);
    let like = |k: usize| slots.iter().position(|s| *s == Some(k as u32)).map(|j| def.material[j].clone());
    let mut materials = Vec::new();
    for k in 0..own {
        let Some(i) = k.checked_sub(offset) else { continue };
        let m = if replaced.contains(&(k as u32)) { &b.materials[i] } else { &st.materials[i] };
        let original = like(k);
        if original.is_none() && k == 0 && *m == Material::default() {
            continue;
        }
        let mut d = material_def(m, original.as_ref(), to)?;
        if k == 0 && m.name != "default" {
            d.scene_default = Some(true);
        }
        materials.push(d);
    }
    let earlier: Vec<u32> = def.model_material.iter().filter_map(|d| d.index.as_ref().map(|i| *i.get_ref())).collect();
    let mut model_materials = Vec::new();
    for k in own..st.materials.len() + offset {
        let (i, index) = (k - offset, (k - own) as u32);
        if b.materials.get(i).map(|m| &m.bsdf) != Some(&st.materials[i].bsdf) || earlier.contains(&index) {
            let mut d = material_def(&Material { texture: None, ..st.materials[i].clone() }, None, to)?;
            d.index = Some(sp(index));
            model_materials.push(d);
        }
    }
    (def.material, def.model_material) = (materials, model_materials);
    if let Some(v) = active {
        let j = v + file_variants - b.variants.len();
        let slots = material_slots(&def.material);
        for d in &mut def.variant[j].material {
            // Its entry for material k (by name, as the reader finds it) takes the edits.
            let n = d.name.get_ref();
            let k = match def.material.iter().position(|x| x.name.get_ref() == n) {
                Some(p) => slots[p],
                None => (n == "default").then_some(0),
            };
            if let Some(m) = k.and_then(|k| st.materials.get(k as usize)) {
                *d = material_def(m, Some(d), to)?;
            }
        }
        def.active_variant = Some(sp(b.variants[v].name.clone()));
    } else {
        def.active_variant = None;
    }
    def.background = Some(sp(Triple(b.background)));
    def.ambient = Some(sp(Triple(b.ambient)));
    let c = st.camera;
    def.camera = Some(sp(CameraDef {
        eye: Some(c.eye.to_array()),
        target: Some(c.target.to_array()),
        up: Some(c.up.to_array()),
        fov: Some(sp(c.fov_y)),
        orthographic: c.orthographic.then_some(true),
    }));
    def.bookmark = st
        .bookmarks
        .iter()
        .map(|m| {
            let c = m.camera;
            sp(BookmarkDef {
                name: sp(m.name.clone()),
                eye: Some(c.eye.to_array()),
                target: Some(c.target.to_array()),
                up: Some(c.up.to_array()),
                fov: Some(sp(c.fov_y)),
                orthographic: c.orthographic.then_some(true),
            })
        })
        .collect();
    def.light = st.lights.iter().map(|l| sp(light_def(l))).collect();
    def.environment = st.environment.map(|(e, file)| EnvironmentDef {
        file: sp(relative(file, dir)),
        intensity: Some(sp(e.map.intensity as f64)),
        rotation: Some(degrees(e.map.rotation)),
        samples: Some(sp(e.samples)),
        background: (!e.visible).then_some(false),
    });
    // The default view is no `[view]`.
    let (exposure, tone) = st.view;
    def.view = (exposure != 0.0 || tone != "auto").then(|| ViewDef::new(exposure, tone));
    def.clip =
        st.clip_planes.iter().map(|c| sp(ClipDef { point: c.point.to_array(), normal: c.normal.to_array() })).collect();
    def.part = st
        .parts
        .iter()
        .filter(|p| !p.visible || p.rotate != DVec3::ZERO || p.translate != DVec3::ZERO || p.material.is_some())
        .map(|p| {
            let moved = |v: DVec3| (v != DVec3::ZERO).then(|| v.to_array());
            sp(PartDef {
                index: p.index as u32,
                // A model opened alone names its parts otherwise than as a scene's object.
                name: p.name.clone().filter(|_| !matches!(st.source, Source::Model { .. })),
                visible: Some(p.visible),
                rotate: moved(p.rotate),
                translate: moved(p.translate),
                material_index: p.material.map(|m| sp(m + offset as u32)),
            })
        })
        .collect();
    let text = toml::to_string(&def).map_err(|e| ImportError::in_file(to, e.to_string()))?;
    Ok(format!("# Saved by the Freeform workbench.\n{text}"))
}

/// Writes [`scene_text`] to `to` through a temporary file renamed into place.
pub fn save_scene(st: &State, to: &Path) -> Result<(), ImportError> {
    let text = scene_text(st, to)?;
    let mut tmp = to.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let io = |e: std::io::Error| ImportError::in_file(to, format!("cannot write: {e}"));
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, to).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

/// Degrees that the reader's `to_radians` turns back into `radians` exactly, where a nearby
/// value does (those the UI and the reader made do).
fn degrees(radians: f64) -> f64 {
    let d = radians.to_degrees();
    let mut near = [d, d, d];
    for _ in 0..4 {
        near = [near[0].next_down(), near[1], near[2].next_up()];
        if let Some(x) = near.iter().find(|x| x.to_radians() == radians) {
            return *x;
        }
    }
    d
}

fn blank_scene() -> SceneDef {
    toml::from_str("").unwrap_or_else(|_| unreachable!("an empty scene file is valid"))
}

fn blank_object() -> ObjectDef {
    toml::from_str("").unwrap_or_else(|_| unreachable!("an empty object is valid"))
}

/// A material's definition; `like` gives what the material itself does not hold (its
/// texture's file, its BTF's source) and is otherwise replaced.
fn material_def(m: &Material, like: Option<&MaterialDef>, to: &Path) -> Result<MaterialDef, ImportError> {
    let mut d: MaterialDef = toml::from_str("name = ''").unwrap_or_else(|_| unreachable!("a name is a material"));
    d.name = sp(m.name.clone());
    if let Some(l) = like {
        (d.texture, d.texture_scale, d.btf, d.btf_size, d.scene_default) =
            (l.texture.clone(), l.texture_scale.clone(), l.btf.clone(), l.btf_size.clone(), l.scene_default);
    }
    let c = |v: DVec3| Some(sp(Triple(v)));
    let kind = |k: &str| Some(sp(k.to_owned()));
    match &m.bsdf {
        Bsdf::Phong { diffuse, specular, shininess } => {
            (d.diffuse, d.specular, d.shininess) = (c(*diffuse), c(*specular), Some(sp(*shininess)));
        }
        Bsdf::CarPaint { base, flake, flake_shininess, coat_ior } => {
            d.kind = kind("car_paint");
            (d.diffuse, d.flake, d.flake_shininess, d.ior) =
                (c(*base), c(*flake), Some(sp(*flake_shininess)), Some(sp(*coat_ior)));
        }
        Bsdf::Glass { ior, tint, thin } => {
            d.kind = kind(if *thin { "thin_glass" } else { "glass" });
            (d.ior, d.tint) = (Some(sp(*ior)), c(*tint));
        }
        Bsdf::Mirror { tint } => (d.kind, d.tint) = (kind("mirror"), c(*tint)),
        Bsdf::ShadowCatcher { shadow, reflection } => {
            (d.kind, d.shadow, d.reflection) = (kind("shadow_catcher"), Some(sp(*shadow)), Some(sp(*reflection)));
        }
        Bsdf::Btf { mapping, .. } => {
            if d.btf.is_none() {
                return Err(ImportError::in_file(to, format!("material `{}`: its BTF has no source to name", m.name)));
            }
            d.kind = kind("btf");
            d.btf_scale = Some(sp(mapping.scale));
            d.btf_rotation = Some(degrees(mapping.rotation));
            d.btf_scheme = Some(sp(mapping.scheme.name().to_owned()));
        }
    }
    if !m.bsdf.has_diffuse() || matches!(m.bsdf, Bsdf::Btf { .. }) {
        (d.texture, d.texture_scale) = (None, None);
    }
    Ok(d)
}

fn light_def(l: &Light) -> LightDef {
    match l {
        Light::Directional { towards, intensity } => LightDef {
            kind: Some(LightKind::Directional),
            direction: Some(sp(towards.to_array())),
            position: None,
            intensity: Some(sp(Triple(*intensity))),
        },
        Light::Point { position, intensity } => LightDef {
            kind: Some(LightKind::Point),
            direction: None,
            position: Some(sp(position.to_array())),
            intensity: Some(sp(Triple(*intensity))),
        },
    }
}

/// The built-in scene's objects: its bicubic parts inline, the ground as its plane.
fn builtin_objects(s: &Scene) -> Result<Vec<Spanned<ObjectDef>>, ImportError> {
    let name = |m: u32| s.shading.materials.get(m as usize).map(|m| sp(m.name.clone()));
    let mut out = Vec::new();
    for part in &s.parts {
        let patches: Vec<&ScenePatch> =
            part.patches.iter().flat_map(|r| s.patches.get(r.start as usize..r.end as usize).unwrap_or(&[])).collect();
        let mut o = ObjectDef { name: Some(part.name.clone()), ..blank_object() };
        if part.triangles.iter().any(|r| !r.is_empty()) {
            let (center, normal, size, material) = crate::default_scene::GROUND;
            let plane = PlaneDef { center: Some(center), normal: Some(sp(normal)), size: Some(sp(size)) };
            (o.plane, o.material) = (Some(plane), name(material));
        } else {
            let cps: Option<Vec<Vec<[f64; 3]>>> = patches
                .iter()
                .map(|p| p.patch.as_bicubic().map(|b| b.cp.iter().map(|c| c.to_array()).collect()))
                .collect();
            let cps =
                cps.ok_or_else(|| ImportError::in_file(Path::new("(built-in scene)"), "a patch is not bicubic"))?;
            o.patches = Some(sp(cps));
            o.material = patches.first().and_then(|p| name(p.material));
        }
        out.push(sp(o));
    }
    Ok(out)
}

/// `path` relative to folder `dir` (both made absolute; absolute when they share no root),
/// with `/` between names.
fn relative(path: &Path, dir: &Path) -> String {
    let abs =
        |p: &Path| std::fs::canonicalize(p).or_else(|_| std::path::absolute(p)).unwrap_or_else(|_| p.to_path_buf());
    let (p, d) = (abs(path), abs(dir));
    let (pc, dc): (Vec<_>, Vec<_>) = (p.components().collect(), d.components().collect());
    let common = pc.iter().zip(&dc).take_while(|(a, b)| a == b).count();
    if common == 0 {
        return p.to_string_lossy().into_owned();
    }
    let mut r = PathBuf::new();
    for _ in common..dc.len() {
        r.push("..");
    }
    for c in &pc[common..] {
        r.push(c);
    }
    r.to_string_lossy().replace('\\', "/")
}
