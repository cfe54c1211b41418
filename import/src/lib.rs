//! File formats for Freeform: reading models and scenes into a [`renderer::scene::Scene`].
//!
//! Entry points:
//! - [`load`]: a `.toml` scene file, a `.obj` mesh, or (any other name) a Bézier patch text
//!   file; returns the scene and the warnings met on the way.
//! - [`default_scene()`]: the built-in scene, the Utah teapot on a ground plane.
//! - The parsers on their own: [`bezier_text::parse_bezier_text`] (Utah/Newell and DEC 1990
//!   formats), [`obj::parse_obj`], [`mtl::parse_mtl`], [`scene_file::parse_scene`].
//!
//! Every error is an [`ImportError`] naming the file and, when known, the line.
//!
//! # Scene files
//!
//! TOML; every key is optional, unknown keys are errors; colours and `scale` take a number
//! or `[x, y, z]`:
//!
//! ```toml
//! background = [0.05, 0.06, 0.08]   # linear RGB
//! ambient = 0.05
//! [camera]                  # absent: the renderer frames the geometry
//! eye = [0, 2, 8]           # absent eye/target: from framing the geometry
//! target = [0, 0.5, 0]
//! up = [0, 1, 0]
//! fov = 35                  # vertical, degrees, in (0, 180)
//! [[material]]              # "default" (index 0) may be redefined
//! name = "red"
//! diffuse = [0.8, 0.1, 0.1]
//! specular = 0.3
//! shininess = 60
//! [[light]]
//! kind = "directional"      # or "point"; absent: from direction/position
//! direction = [1, 2, 1]     # towards the light
//! intensity = 1.0
//! [[object]]
//! name = "pot"              # the part's name in the workbench; absent: the file name
//! file = "teapot.txt"       # relative to the scene file; .obj or Bézier text
//! material = "red"          # absent: the OBJ's own materials, else "default"
//! translate = [0, 0, 0]     # applied last
//! rotate = [-90, 0, 0]      # degrees about x, then y, then z
//! scale = 1.0               # applied first
//! [[object]]
//! plane = { center = [0, 0, 0], normal = [0, 1, 0], size = 10 }   # two triangles
//! [[object]]
//! patches = [[[0, 0, 0], [1, 0, 0], ...]]   # inline bicubic patches, 16 points each
//! [object.trim]             # the object's patches share one trimmed surface
//! grid = [1, 1]             # patch k covers [k % nu, +1] x [k / nu, +1]; absent: [0, 1]^2
//! loops = [[ [[0, 0], [1, 0]], [[1, 0], [1, 1]], [[1, 1], [0, 1]], [[0, 1], [0, 0]] ]]
//! circles = [[0.5, 0.5, 0.2]]   # [s, t, radius], four cubic arcs
//! polygons = [[[0.1, 0.1], [0.2, 0.1], [0.15, 0.2]]]
//! [[variant]]               # an alternative material set, switched live in the workbench
//! name = "blue"
//! [[variant.material]]      # replaces the material of this name; keys as in [[material]]
//! name = "red"
//! kind = "car_paint"
//! diffuse = [0.1, 0.2, 0.8]
//! ```
//!
//! What the workbench's `File > Save scene` adds (see [`scene_file::save`]):
//!
//! ```toml
//! active_variant = "blue"   # the [[variant]] shown on opening
//! [[material]]
//! name = "ceramic"
//! scene_default = true      # index 0 (objects without `material`) under its own name
//! [[model_material]]        # new kind and parameters for a material an object file brought
//! index = 0                 # 0: the first of those; keys as in [[material]], no texture or BTF
//! name = "steel"
//! kind = "mirror"
//! [[clip]]                  # a cutting plane: what lies on the `normal` side is cut away
//! point = [0, 0.5, 0]
//! normal = [0, 1, 0]
//! [[part]]                  # a part as the workbench lists them (index), shown edited
//! index = 0
//! name = "teapot"           # checked on opening
//! visible = true
//! rotate = [0, 30, 0]       # degrees about x, y, z, about the part's centre; then translate
//! translate = [0.5, 0, 0]
//! material_index = 1        # the material the whole part takes
//! ```
//!
//! Trim loops are Bézier segments of 2 to 4 `[s, t]` points; a point is kept when it lies
//! inside an odd number of loops. Gaps and degenerate segments are repaired with warnings.

pub mod bezier_text;
pub mod cache;
pub mod default_scene;
pub mod envmap;
pub mod error;
pub mod iges;
pub mod mtl;
pub mod obj;
pub mod progress;
pub mod scene_file;
pub mod shapes;
pub mod step;
mod text;
pub mod texture;
pub mod transform;

use std::path::Path;

use renderer::scene::{Material, Scene, ScenePatch};

pub use default_scene::default_scene;
pub use error::ImportError;

/// A loaded scene and the warnings (`FILE:LINE: message`) met while loading it.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub scene: Scene,
    pub warnings: Vec<String>,
    /// An IGES or STEP file's conversion report.
    pub report: Option<iges::Report>,
    /// A scene file's text and the workbench edits it holds.
    pub scene_file: Option<scene_file::SceneExtras>,
}

/// How models are loaded.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadOptions {
    /// IGES conversion tolerance relative to the model's bounding-box diagonal.
    pub tolerance: f64,
    /// Exact patches (the default) or the paper's bicubics.
    pub conversion: iges::Conversion,
    /// Folder of the converted-model cache ([`cache`]); `None`: always convert.
    pub cache_dir: Option<std::path::PathBuf>,
    /// Where the load says what it is doing (a window shows it while it waits).
    pub progress: progress::Progress,
}

impl Default for LoadOptions {
    fn default() -> Self {
        let o = iges::Options::default();
        Self { tolerance: o.tolerance, conversion: o.conversion, cache_dir: None, progress: Default::default() }
    }
}

/// An IGES or STEP file, converted or read from the cache; a cache that is absent, stale or
/// corrupt is rebuilt (corrupt ones with a warning).
fn load_cad_cached(path: &Path, opts: &LoadOptions, kind: FileKind) -> Result<Loaded, ImportError> {
    opts.progress.stage(format!("reading {}", progress::file_name(path)), 0);
    let bytes = error::read_file(path)?;
    let key = cache::CacheKey::new(&bytes, opts.tolerance, opts.conversion);
    let cache_file = opts.cache_dir.as_ref().map(|dir| cache::cache_path(dir, path, &key));
    let mut notes = Vec::new();
    if let Some(cp) = &cache_file {
        match cache::read(cp, Some(&key)) {
            Ok(c) => {
                let mut warnings = c.warnings;
                warnings.push(error::warning(path, None, &format!("read from the model cache {}", cp.display())));
                return Ok(Loaded { scene: c.scene, warnings, report: Some(c.report), scene_file: None });
            }
            Err(cache::CacheMiss::Absent | cache::CacheMiss::OtherKey) => {}
            Err(miss) => {
                notes.push(error::warning(path, None, &format!("model cache {} {miss}; rebuilt", cp.display())))
            }
        }
    }
    let iges_opts = iges::Options { tolerance: opts.tolerance, conversion: opts.conversion };
    let r = if kind == FileKind::Step {
        let s = step::parse_step_with(&bytes, path, &iges_opts, &opts.progress)?;
        iges::IgesImport { scene: s.scene, warnings: s.warnings, report: s.report }
    } else {
        iges::parse_iges_with(&bytes, path, &iges_opts, &opts.progress)?
    };
    if r.scene.patches.is_empty() {
        let msg = format!(
            "no surface this importer supports ({} failed; skipped entity types: {})",
            r.report.failed,
            r.report.skipped_summary()
        );
        return Err(ImportError::in_file(path, msg));
    }
    r.scene.validate().map_err(|e| ImportError::in_file(path, e.to_string()))?;
    let mut warnings = r.warnings;
    if let Some(cp) = &cache_file
        && let Err(e) = cache::write(cp, &key, &r.scene, &r.report, &warnings)
    {
        notes.push(error::warning(path, None, &format!("cannot write the model cache {}: {e}", cp.display())));
    }
    warnings.extend(notes);
    Ok(Loaded { scene: r.scene, warnings, report: Some(r.report), scene_file: None })
}

/// Loads `path` by its extension: `.toml` a scene file, `.obj` a mesh, `.igs`/`.iges` an IGES
/// file ([`iges`]; [`Loaded::report`] is its conversion report), `.stp`/`.step` a STEP file
/// ([`step`], the same report), `.ffmodel` a converted model
/// ([`cache`]), anything else a Bézier patch text file. A bare model keeps its own coordinates and has no camera and no
/// lights.
pub fn load(path: &Path) -> Result<Loaded, ImportError> {
    load_with(path, &LoadOptions::default())
}

/// What a file holds, by its extension (any case): the one place that decides it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// `.toml`: a scene file.
    Scene,
    /// `.igs`, `.iges`: IGES.
    Iges,
    /// `.stp`, `.step` (or `.stp.gz`, `.step.gz`, gzip-compressed): STEP (ISO 10303-21).
    Step,
    /// `.ffmodel`: a converted model (`freeform import --out`, the model cache).
    Converted,
    /// `.obj`: a triangle mesh.
    Mesh,
    /// `.hdr`: a Radiance environment map.
    Radiance,
    /// `.exr`: an OpenEXR environment map.
    OpenExr,
    /// Anything else: Bézier patch text.
    PatchText,
}

impl FileKind {
    pub fn of(path: &Path) -> FileKind {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("toml") => FileKind::Scene,
            Some("igs" | "iges") => FileKind::Iges,
            Some("stp" | "step" | "p21") => FileKind::Step,
            // A gzip-compressed STEP file (`.stp.gz`, `.step.gz`).
            Some("gz")
                if path
                    .file_stem()
                    .map(Path::new)
                    .and_then(|s| s.extension())
                    .and_then(|e| e.to_str())
                    .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "stp" | "step" | "p21")) =>
            {
                FileKind::Step
            }
            Some("ffmodel") => FileKind::Converted,
            Some("obj") => FileKind::Mesh,
            Some("hdr") => FileKind::Radiance,
            Some("exr") => FileKind::OpenExr,
            _ => FileKind::PatchText,
        }
    }

    /// Trimmed CAD surfaces: IGES, STEP, or a model converted from one.
    pub fn is_cad(self) -> bool {
        matches!(self, FileKind::Iges | FileKind::Step | FileKind::Converted)
    }

    /// A CAD exchange file (IGES, STEP), converted on loading as the conversion options say.
    pub fn is_exchange(self) -> bool {
        matches!(self, FileKind::Iges | FileKind::Step)
    }

    pub fn is_environment(self) -> bool {
        matches!(self, FileKind::Radiance | FileKind::OpenExr)
    }
}

/// [`load`] with a tolerance and a model cache for IGES files.
pub fn load_with(path: &Path, opts: &LoadOptions) -> Result<Loaded, ImportError> {
    let kind = FileKind::of(path);
    match kind {
        FileKind::Iges | FileKind::Step => return load_cad_cached(path, opts, kind),
        FileKind::Converted => {
            opts.progress.stage(format!("reading {}", path.display()), 0);
            let c = cache::read(path, None).map_err(|e| ImportError::in_file(path, format!("converted model: {e}")))?;
            return Ok(Loaded { scene: c.scene, warnings: c.warnings, report: Some(c.report), scene_file: None });
        }
        FileKind::Radiance | FileKind::OpenExr => {
            return Err(ImportError::in_file(
                path,
                "an environment map, not a model: give it as a scene's `environment`",
            ));
        }
        _ => {}
    }
    let text = error::read_text(path)?;
    let (scene, warnings) = match kind {
        FileKind::Scene => return scene_file::parse_scene_with(&text, path, opts),
        FileKind::Mesh => {
            let mesh = obj::parse_obj(&text, path)?;
            let materials = if mesh.materials.is_empty() { vec![Material::default()] } else { mesh.materials };
            (
                Scene::new(
                    renderer::scene::Geometry { triangles: mesh.triangles, ..Default::default() },
                    renderer::scene::Shading { materials, ..Default::default() },
                ),
                mesh.warnings,
            )
        }
        _ => {
            let (patches, warnings) = bezier_text::parse_bezier_text(&text, path)?;
            let patches = patches.into_iter().map(|patch| ScenePatch { patch: patch.into(), material: 0 }).collect();
            (Scene::from(renderer::scene::Geometry { patches, ..Default::default() }), warnings)
        }
    };
    scene.validate().map_err(|e| ImportError::in_file(path, e.to_string()))?;
    Ok(Loaded { scene, warnings, report: None, scene_file: None })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models").join(name)
    }

    #[test]
    fn load_dispatches_by_extension() {
        let l = load(&data("teapot_newell_32patches_306verts.txt")).expect("teapot loads");
        assert_eq!(l.scene.patches.len(), 32);
        assert!(l.scene.triangles.is_empty() && l.scene.shading.lights.is_empty() && l.scene.camera.is_none());
        // Bare model: the file's own (z-up) coordinates.
        assert_eq!(l.scene.bounds().max.z, 3.15);
        let l = load(&data("teacup_dec1990.txt")).expect("teacup loads");
        assert_eq!(l.scene.patches.len(), 26);
        let e = load(&data("no_such_file.obj")).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("no_such_file.obj"), "{e}");
    }

    #[test]
    fn empty_obj_is_an_error_naming_the_file() {
        let dir = std::env::temp_dir().join(format!("import-lib-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let p = dir.join("empty.obj");
        std::fs::write(&p, "# nothing\nv 0 0 0\n").expect("write");
        let e = load(&p).err().map(|e| e.to_string()).unwrap_or_default();
        std::fs::write(dir.join("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("write");
        let l = load(&dir.join("tri.obj"));
        let _ = std::fs::remove_dir_all(&dir);
        assert!(e.contains("empty.obj: the scene has no geometry"), "{e}");
        let l = l.expect("triangle loads");
        assert_eq!((l.scene.triangles.len(), l.scene.shading.materials.len()), (1, 1));
    }
}
