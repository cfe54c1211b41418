//! The document the workbench edits: the scene as loaded, and what the user changed on top of
//! it (part visibility and placement, the variant, material edits, lights, the environment,
//! cutting planes). The renderer's scene is composed from both ([`Document::compose`], its
//! shading by [`Document::shade`]), so every change can be undone by changing it back and the
//! loaded scene is never modified.

use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::{DMat3, DVec3};
use import::scene_file::save::{self, Source};
use import::scene_file::{Bookmark, PartEdit, SceneExtras};
use renderer::camera::Camera;
use renderer::material::bsdf::Bsdf;
use renderer::material::btf::Scheme;
use renderer::math::Aabb;
use renderer::scene::{ClipPlane, Environment, Light, Material, Part, PatchOrigin, Scene};

use super::settings::Tone;

/// A part as the scene panel shows it, with the user's changes.
#[derive(Clone, Debug, PartialEq)]
pub struct PartState {
    pub part: Part,
    pub visible: bool,
    /// Degrees about x, then y, then z, about the part's own centre (of its loaded bounds).
    pub rotate: DVec3,
    /// Applied after the rotation.
    pub translate: DVec3,
    pub centre: DVec3,
    /// A material assigned to the whole part; `None`: the materials it was loaded with.
    pub material: Option<u32>,
}

impl PartState {
    pub fn is_moved(&self) -> bool {
        self.rotate != DVec3::ZERO || self.translate != DVec3::ZERO
    }

    /// The part's bounds in `base` (the scene it belongs to) as placed now: its box's
    /// corners moved.
    pub fn bounds(&self, base: &Scene) -> Aabb {
        let b = part_bounds(base, &self.part);
        if b.is_empty() || !self.is_moved() {
            return b;
        }
        let m = self.rotation();
        Aabb::from_points(b.corners().map(|c| m * (c - self.centre) + self.centre + self.translate))
    }

    /// The part's placement as a rotation matrix and the map of a point.
    fn rotation(&self) -> DMat3 {
        euler_matrix(self.rotate)
    }
}

/// The rotation of Euler angles in degrees: about x, then y, then z (as parts are placed).
pub fn euler_matrix(degrees: DVec3) -> DMat3 {
    let r = degrees * (std::f64::consts::PI / 180.0);
    DMat3::from_rotation_z(r.z) * DMat3::from_rotation_y(r.y) * DMat3::from_rotation_x(r.x)
}

/// The name the geometry in no part gets.
pub const UNNAMED_PART: &str = "(unnamed)";

#[derive(Clone, Debug)]
pub struct Document {
    /// The file it came from; `None`: the built-in default scene.
    pub path: Option<PathBuf>,
    /// The scene as loaded (materials before any variant).
    pub base: Scene,
    pub parts: Vec<PartState>,
    /// Index into `base.variants`; `None`: the scene's own materials.
    pub variant: Option<usize>,
    /// The materials in use: the base ones with the variant applied, then the user's edits.
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub environment: Option<Environment>,
    pub clip_planes: Vec<ClipPlane>,
    /// Warnings met while loading.
    pub warnings: Vec<String>,
    /// An IGES file's conversion report.
    pub report: Option<String>,
    /// The model's length unit where the file names one (IGES: `MM`, `IN`, ...).
    pub units: Option<String>,
    /// The composed scene's material slots: (part, the loaded scene's slot) for each, so that
    /// assigning a material to a part is a shading edit ([`Document::shade`]).
    slots: Vec<(u32, u32)>,
    /// The environment map's file (for saving).
    pub environment_file: Option<PathBuf>,
    /// A scene file's text, from which a save keeps its objects and variants.
    pub scene_text: Option<String>,
    /// The scene file last saved to (Save writes there again).
    pub saved_as: Option<PathBuf>,
    /// How the scene asks to be shown: exposure in stops and tone mapping (`[view]`; 0 and
    /// auto for any other file). The workbench takes it on opening.
    pub view: (f32, Tone),
    /// Named views (`[[bookmark]]`), keys 1 to 9 in this order.
    pub bookmarks: Vec<Bookmark>,
}

/// What the user can change (and undo): everything in a [`Document`] on top of the loaded
/// scene.
#[derive(Clone, Debug)]
pub struct DocState {
    /// Each part's visibility, rotation, translation and material.
    parts: Vec<(bool, DVec3, DVec3, Option<u32>)>,
    variant: Option<usize>,
    materials: Vec<Material>,
    lights: Vec<Light>,
    environment: Option<Environment>,
    environment_file: Option<PathBuf>,
    clip_planes: Vec<ClipPlane>,
    bookmarks: Vec<Bookmark>,
}

impl PartialEq for DocState {
    fn eq(&self, o: &Self) -> bool {
        // The same map is the same Arc (comparing texels would take milliseconds).
        let env = match (&self.environment, &o.environment) {
            (Some(a), Some(b)) => {
                std::sync::Arc::ptr_eq(&a.map, &b.map) && a.samples == b.samples && a.visible == b.visible
            }
            (a, b) => a.is_none() && b.is_none(),
        };
        env && (&self.parts, self.variant, &self.materials, &self.lights, &self.environment_file, &self.clip_planes)
            == (&o.parts, o.variant, &o.materials, &o.lights, &o.environment_file, &o.clip_planes)
            && self.bookmarks == o.bookmarks
    }
}

impl DocState {
    /// True if going from `self` to `o` moves, shows or hides a part (the geometry is built
    /// again).
    pub fn geometry_differs(&self, o: &DocState) -> bool {
        self.parts.iter().zip(&o.parts).any(|(a, b)| (a.0, a.1, a.2) != (b.0, b.1, b.2))
    }
}

impl Document {
    pub fn new(base: Scene, path: Option<PathBuf>, warnings: Vec<String>) -> Self {
        let parts = part_states(&base);
        let (materials, lights, environment) =
            (base.shading.materials.clone(), base.shading.lights.clone(), base.shading.environment.clone());
        let (patch_part, tri_part) = owners(&parts, &base);
        let mut slots = Vec::new();
        let mut seen = std::collections::HashSet::new();
        let used = patch_part.iter().zip(base.patches.iter().map(|p| p.material));
        for pair in used.chain(tri_part.iter().zip(base.triangles.iter().map(|t| t.material))) {
            let pair = (*pair.0, pair.1);
            if seen.insert(pair) {
                slots.push(pair);
            }
        }
        Self {
            path,
            parts,
            variant: None,
            materials,
            lights,
            environment,
            clip_planes: base.shading.clip_planes.clone(),
            base,
            warnings,
            report: None,
            units: None,
            view: (0.0, Tone::Auto),
            slots,
            environment_file: None,
            scene_text: None,
            saved_as: None,
            bookmarks: Vec::new(),
        }
    }

    /// The document as a scene file saved it: its parts' edits and the variant shown. Parts
    /// that do not match (another version of a model) are left as loaded, with a warning.
    pub fn apply_saved(&mut self, x: &SceneExtras) {
        for e in &x.parts {
            match self.parts.get_mut(e.index) {
                Some(p) if e.name.as_ref().is_none_or(|n| *n == p.part.name) => {
                    (p.visible, p.rotate, p.translate) = (e.visible, e.rotate, e.translate);
                    p.material = e.material.filter(|&m| (m as usize) < self.materials.len());
                }
                _ => self.warnings.push(format!(
                    "the saved edits of part {} ({}) are left out: the scene has no such part",
                    e.index,
                    e.name.as_deref().unwrap_or("unnamed")
                )),
            }
        }
        if x.variant.is_some() {
            self.set_variant(x.variant);
        }
        self.environment_file.clone_from(&x.environment_file);
        self.view =
            (x.exposure.unwrap_or(0.0) as f32, x.tone.as_deref().and_then(Tone::from_name).unwrap_or(Tone::Auto));
        self.scene_text = Some(x.text.clone());
        self.bookmarks.clone_from(&x.bookmarks);
    }

    /// True if a part is hidden or moved (the loaded scene's build does not fit).
    pub fn geometry_edited(&self) -> bool {
        self.parts.iter().any(|p| !p.visible || p.is_moved())
    }

    pub fn state(&self) -> DocState {
        DocState {
            parts: self.parts.iter().map(|p| (p.visible, p.rotate, p.translate, p.material)).collect(),
            variant: self.variant,
            materials: self.materials.clone(),
            lights: self.lights.clone(),
            environment: self.environment.clone(),
            environment_file: self.environment_file.clone(),
            clip_planes: self.clip_planes.clone(),
            bookmarks: self.bookmarks.clone(),
        }
    }

    pub fn restore(&mut self, s: DocState) {
        for (p, (visible, rotate, translate, material)) in self.parts.iter_mut().zip(s.parts) {
            (p.visible, p.rotate, p.translate, p.material) = (visible, rotate, translate, material);
        }
        (self.variant, self.materials, self.lights) = (s.variant, s.materials, s.lights);
        (self.environment, self.environment_file, self.clip_planes) =
            (s.environment, s.environment_file, s.clip_planes);
        self.bookmarks = s.bookmarks;
    }

    /// Where Save writes without asking: the scene file saved to or opened.
    pub fn save_path(&self) -> Option<&Path> {
        let opened = self.path.as_deref().filter(|p| import::FileKind::of(p) == import::FileKind::Scene);
        self.saved_as.as_deref().or(opened)
    }

    /// Writes the document, seen by `camera`, as a scene file at `to`; `bicubic`: the IGES
    /// conversion it was opened with.
    /// `view`: the exposure in stops and the tone mapping's name.
    pub fn save(
        &self,
        to: &Path,
        camera: Camera,
        bicubic: Option<f64>,
        view: (f64, &str),
    ) -> Result<(), import::ImportError> {
        let source = match (&self.path, &self.scene_text) {
            (Some(path), Some(text)) => Source::Scene { text, path },
            (Some(path), None) => {
                Source::Model { path, bicubic: bicubic.filter(|_| import::FileKind::of(path).is_exchange()) }
            }
            (None, _) => Source::BuiltIn,
        };
        let parts: Vec<PartEdit> = (self.parts.iter().enumerate())
            .map(|(index, p)| PartEdit {
                index,
                name: Some(p.part.name.clone()),
                visible: p.visible,
                rotate: p.rotate,
                translate: p.translate,
                material: p.material,
            })
            .collect();
        let environment = match (&self.environment, &self.environment_file) {
            (Some(e), Some(f)) => Some((e, f.as_path())),
            (Some(_), None) => {
                return Err(import::ImportError::in_file(to, "the environment map has no file to name"));
            }
            (None, _) => None,
        };
        let st = save::State {
            source,
            base: &self.base,
            materials: &self.materials,
            variant: self.variant,
            lights: &self.lights,
            environment,
            clip_planes: &self.clip_planes,
            camera,
            parts: &parts,
            view,
            bookmarks: &self.bookmarks,
        };
        save::save_scene(&st, to)
    }

    /// The length unit after a number (" mm"), empty where the file names none.
    pub fn unit_suffix(&self) -> String {
        self.units.as_deref().map_or(String::new(), |u| format!(" {u}"))
    }

    pub fn title(&self) -> String {
        match self.saved_as.as_ref().or(self.path.as_ref()) {
            Some(p) => p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned()),
            None => "default scene".into(),
        }
    }

    /// Switches to variant `v` (`None`: the scene's own materials); material edits are dropped.
    pub fn set_variant(&mut self, v: Option<usize>) {
        self.variant = v.filter(|&i| i < self.base.shading.variants.len());
        self.materials = self.base.shading.materials.clone();
        if let Some(i) = self.variant {
            self.base.shading.variants[i].apply(&mut self.materials);
        }
    }

    /// Shades the materials of BTF `btf` with interpolation `scheme`; the number changed.
    pub fn set_btf_scheme(&mut self, btf: u32, scheme: Scheme) -> usize {
        let mut changed = 0;
        for m in &mut self.materials {
            if let Bsdf::Btf { btf: b, mapping } = &mut m.bsdf
                && *b == btf
                && mapping.scheme != scheme
            {
                mapping.scheme = scheme;
                changed += 1;
            }
        }
        changed
    }

    /// Gives `scene` (composed from this document, now or earlier) the shading as it is now:
    /// materials and the parts' assignments, lights, environment, cutting planes.
    pub fn shade(&self, scene: &mut Scene) {
        let assigned = |(k, slot): (u32, u32)| {
            self.parts
                .get(k as usize)
                .and_then(|p| p.material)
                .filter(|&a| (a as usize) < self.materials.len())
                .unwrap_or_else(|| self.base.shading.material_index(slot))
        };
        scene.shading.slots = self.slots.iter().map(|&pair| assigned(pair)).collect();
        scene.shading.materials = self.materials.clone();
        scene.shading.lights = self.lights.clone();
        scene.shading.environment = self.environment.clone();
        scene.shading.clip_planes = self.clip_planes.clone();
    }

    /// The scene to render: visible parts only, each placed, with the current shading.
    /// Trims, origins and parts are renumbered to the kept patches.
    pub fn compose(&self) -> Scene {
        let b = &self.base;
        let (patch_part, tri_part) = owners(&self.parts, b);
        let slot: std::collections::HashMap<(u32, u32), u32> =
            self.slots.iter().enumerate().map(|(i, &pair)| (pair, i as u32)).collect();
        let slot = |k: u32, m: u32| slot.get(&(k, m)).copied().unwrap_or(0);
        let visible = |k: u32| self.parts.get(k as usize).is_none_or(|p| p.visible);
        let patch_map = renumber(&patch_part, visible);
        let tri_map = renumber(&tri_part, visible);
        let placements: Vec<Option<(DMat3, DVec3, DVec3)>> =
            self.parts.iter().map(|p| p.is_moved().then(|| (p.rotation(), p.centre, p.translate))).collect();
        let place = |k: u32, x: DVec3| match placements.get(k as usize) {
            Some(Some((m, c, t))) => *m * (x - *c) + *c + *t,
            _ => x,
        };
        let turn = |k: u32, n: DVec3| match placements.get(k as usize) {
            Some(Some((m, _, _))) => *m * n,
            _ => n,
        };
        // Everything else (BTFs, textures, variants, ...) as loaded.
        let mut s = b.clone();
        self.shade(&mut s);
        s.geometry_mut().patches.clear();
        s.geometry_mut().triangles.clear();
        for (i, p) in b.patches.iter().enumerate() {
            if patch_map[i] != u32::MAX {
                let k = patch_part[i];
                let mut q = p.clone();
                q.material = slot(k, p.material);
                if matches!(placements.get(k as usize), Some(Some(_))) {
                    q.patch = p.patch.map_points(|c| place(k, c));
                }
                s.geometry_mut().patches.push(q);
            }
        }
        for (i, t) in b.triangles.iter().enumerate() {
            if tri_map[i] != u32::MAX {
                let k = tri_part[i];
                let mut q = *t;
                q.material = slot(k, t.material);
                q.tri.v = t.tri.v.map(|v| place(k, v));
                q.normals = t.normals.map(|ns| ns.map(|n| turn(k, n)));
                s.geometry_mut().triangles.push(q);
            }
        }
        s.geometry_mut().patch_trims = b
            .patch_trims
            .iter()
            .filter(|t| patch_map.get(t.patch as usize).is_some_and(|&m| m != u32::MAX))
            .map(|t| renderer::trim::PatchTrim { patch: patch_map[t.patch as usize], ..*t })
            .collect();
        s.geometry_mut().origins = b
            .origins
            .iter()
            .filter_map(|o| Some(PatchOrigin { patches: map_range(&patch_map, &o.patches)?, ..o.clone() }))
            .collect();
        s.geometry_mut().parts = self
            .parts
            .iter()
            .filter(|p| p.visible)
            .map(|p| Part {
                name: p.part.name.clone(),
                patches: p.part.patches.iter().filter_map(|r| map_range(&patch_map, r)).collect(),
                triangles: p.part.triangles.iter().filter_map(|r| map_range(&tri_map, r)).collect(),
            })
            .collect();
        s
    }

    /// Which part holds patch `patch` of the composed scene (as [`Document::compose`] numbers it).
    pub fn part_of_composed_patch(&self, patch: u32) -> Option<usize> {
        self.composed_patch_parts().get(patch as usize).filter(|&&o| o != u32::MAX).map(|&o| o as usize)
    }

    /// The part of each patch of the composed scene (hidden parts' patches are not in it),
    /// `u32::MAX` for none.
    pub fn composed_patch_parts(&self) -> Vec<u32> {
        let visible = |o: &u32| self.parts.get(*o as usize).is_none_or(|p| p.visible);
        owners(&self.parts, &self.base).0.into_iter().filter(visible).collect()
    }
}

/// The part of each of `base`'s patches and triangles (`u32::MAX`: none).
fn owners(parts: &[PartState], base: &Scene) -> (Vec<u32>, Vec<u32>) {
    let mut patch_part = vec![u32::MAX; base.patches.len()];
    let mut tri_part = vec![u32::MAX; base.triangles.len()];
    for (k, p) in parts.iter().enumerate() {
        for r in &p.part.patches {
            mark(&mut patch_part, r, k as u32);
        }
        for r in &p.part.triangles {
            mark(&mut tri_part, r, k as u32);
        }
    }
    (patch_part, tri_part)
}

fn mark(owner: &mut [u32], r: &Range<u32>, k: u32) {
    let (a, b) = (r.start as usize, (r.end as usize).min(owner.len()));
    if a < b {
        owner[a..b].iter_mut().for_each(|o| *o = k);
    }
}

/// New index of every kept element (`u32::MAX`: dropped), in order.
fn renumber(owner: &[u32], keep: impl Fn(u32) -> bool) -> Vec<u32> {
    let mut n = 0;
    owner
        .iter()
        .map(|&k| {
            if keep(k) {
                n += 1;
                n - 1
            } else {
                u32::MAX
            }
        })
        .collect()
}

/// The kept elements of a contiguous range, which stay contiguous after renumbering.
fn map_range(map: &[u32], r: &Range<u32>) -> Option<Range<u32>> {
    let slice = map.get(r.start as usize..(r.end as usize).min(map.len()))?;
    let first = slice.iter().find(|&&m| m != u32::MAX)?;
    let last = slice.iter().rev().find(|&&m| m != u32::MAX)?;
    Some(*first..*last + 1)
}

/// The scene's parts, and one unnamed part for the geometry in none.
fn part_states(s: &Scene) -> Vec<PartState> {
    let mut patch_free = vec![true; s.patches.len()];
    let mut tri_free = vec![true; s.triangles.len()];
    for p in &s.parts {
        for r in &p.patches {
            mark_free(&mut patch_free, r);
        }
        for r in &p.triangles {
            mark_free(&mut tri_free, r);
        }
    }
    let mut parts = s.parts.clone();
    let rest = Part { name: UNNAMED_PART.into(), patches: runs(&patch_free), triangles: runs(&tri_free) };
    if !rest.patches.is_empty() || !rest.triangles.is_empty() {
        parts.push(rest);
    }
    parts
        .into_iter()
        .map(|part| {
            let b = part_bounds(s, &part);
            let centre = if b.is_empty() { DVec3::ZERO } else { b.center() };
            PartState { part, visible: true, rotate: DVec3::ZERO, translate: DVec3::ZERO, centre, material: None }
        })
        .collect()
}

fn mark_free(free: &mut [bool], r: &Range<u32>) {
    let (a, b) = (r.start as usize, (r.end as usize).min(free.len()));
    if a < b {
        free[a..b].iter_mut().for_each(|f| *f = false);
    }
}

fn runs(free: &[bool]) -> Vec<Range<u32>> {
    let mut out: Vec<Range<u32>> = Vec::new();
    for (i, &f) in free.iter().enumerate() {
        let i = i as u32;
        match out.last_mut() {
            Some(r) if f && r.end == i => r.end = i + 1,
            _ if f => out.push(i..i + 1),
            _ => {}
        }
    }
    out
}

pub fn part_bounds(s: &Scene, p: &Part) -> Aabb {
    let mut b = Aabb::EMPTY;
    for r in &p.patches {
        for q in s.patches.get(r.start as usize..(r.end as usize).min(s.patches.len())).unwrap_or(&[]) {
            b = b.union(q.patch.bounds());
        }
    }
    for r in &p.triangles {
        for t in s.triangles.get(r.start as usize..(r.end as usize).min(s.triangles.len())).unwrap_or(&[]) {
            b = b.union(t.tri.bounds());
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use renderer::scene::ScenePatch;

    fn patch_at(x: f64) -> ScenePatch {
        let cp = std::array::from_fn(|k| DVec3::new(x + (k % 4) as f64 / 3.0, (k / 4) as f64 / 3.0, 0.0));
        ScenePatch { patch: renderer::geometry::bezier_patch::BezierPatch::new(cp).into(), material: 0 }
    }

    fn doc() -> Document {
        let base = Scene::from(renderer::scene::Geometry {
            patches: (0..5).map(|i| patch_at(2.0 * i as f64)).collect(),
            parts: vec![Part { name: "a".into(), patches: std::iter::once(1..3).collect(), triangles: vec![] }],
            origins: vec![PatchOrigin { patches: 2..5, name: "src".into(), ..PatchOrigin::default() }],
            ..Default::default()
        });
        Document::new(base, None, Vec::new())
    }

    #[test]
    fn a_btf_scheme_reaches_the_materials_of_that_btf_only() {
        use renderer::material::btf::surface::BtfMapping;
        let btf = |b: u32| Material {
            bsdf: Bsdf::Btf { btf: b, mapping: BtfMapping { scale: 1.0, rotation: 0.0, scheme: Scheme::Quadrilinear } },
            ..Material::default()
        };
        let mut d = doc();
        d.materials = vec![btf(0), Material::default(), btf(1), btf(0)];
        assert_eq!(d.set_btf_scheme(0, Scheme::Barycentric), 2);
        assert_eq!(d.set_btf_scheme(0, Scheme::Barycentric), 0, "nothing left to change");
        let schemes: Vec<_> = d
            .compose()
            .shading
            .materials
            .iter()
            .map(|m| match &m.bsdf {
                Bsdf::Btf { mapping, .. } => Some(mapping.scheme),
                _ => None,
            })
            .collect();
        assert_eq!(schemes, [Some(Scheme::Barycentric), None, Some(Scheme::Quadrilinear), Some(Scheme::Barycentric)]);
    }

    #[test]
    fn geometry_in_no_part_is_one_unnamed_part() {
        let d = doc();
        let names: Vec<_> = d.parts.iter().map(|p| (p.part.name.as_str(), p.part.patches.clone())).collect();
        assert_eq!(names, [("a", std::iter::once(1..3).collect::<Vec<_>>()), (UNNAMED_PART, vec![0..1, 3..5])]);
    }

    #[test]
    fn hiding_a_part_renumbers_patches_origins_and_parts() {
        let mut d = doc();
        d.parts[0].visible = false;
        let s = d.compose();
        assert_eq!(s.patches.len(), 3);
        assert_eq!(s.patches[1].patch.control_net()[0].x, 6.0, "patch 3 becomes patch 1");
        assert_eq!(s.origins[0].patches, 1..3);
        assert_eq!(s.parts.len(), 1);
        assert_eq!(s.parts[0].patches, vec![0..1, 1..3]);
        assert_eq!(d.part_of_composed_patch(1), Some(1));
        assert!(s.validate().is_ok());
    }

    #[test]
    fn an_assigned_material_covers_the_whole_part_and_a_bad_one_is_ignored() {
        let mut d = doc();
        d.materials.push(Material { name: "red".into(), ..Material::default() });
        d.parts[0].material = Some(1);
        let s = d.compose();
        let m: Vec<u32> = s.patches.iter().map(|p| s.shading.material_index(p.material)).collect();
        assert_eq!(m, [0, 1, 1, 0, 0]);
        // The geometry is the same with or without the assignment: only the slot table differs.
        let mut plain = d.clone();
        plain.parts[0].material = None;
        assert_eq!(plain.compose().geometry, s.geometry);
        d.parts[0].material = Some(7);
        let s = d.compose();
        assert!(s.patches.iter().all(|p| s.shading.material_index(p.material) == 0));
    }

    #[test]
    fn a_saved_files_part_edits_apply_and_those_that_do_not_fit_warn() {
        let mut d = doc();
        let edit = |index: usize, name: &str| PartEdit {
            index,
            name: Some(name.into()),
            visible: false,
            rotate: DVec3::new(0.0, 90.0, 0.0),
            translate: DVec3::X,
            material: Some(0),
        };
        let x = SceneExtras { parts: vec![edit(0, "a"), edit(1, "other"), edit(9, "a")], ..SceneExtras::default() };
        d.apply_saved(&x);
        assert!(!d.parts[0].visible && d.parts[0].is_moved() && d.parts[0].material == Some(0));
        assert!(d.parts[1].visible && !d.parts[1].is_moved(), "a part of another name is left as loaded");
        assert_eq!(d.warnings.len(), 2, "{:?}", d.warnings);
        assert!(d.geometry_edited());
    }

    #[test]
    fn moving_a_part_moves_only_its_patches() {
        let mut d = doc();
        d.parts[0].translate = DVec3::new(0.0, 0.0, 1.0);
        d.parts[0].rotate = DVec3::new(0.0, 0.0, 180.0);
        let s = d.compose();
        let c = d.parts[0].centre;
        // Patch 1 (x from 2 to 3) turns about the part's centre (x = 3.5 for patches 1, 2).
        assert!((c.x - 3.5).abs() < 1e-12);
        let p = s.patches[1].patch.control_net()[0].truncate();
        assert!((p - DVec3::new(5.0, 2.0 * c.y, 1.0)).length() < 1e-9, "{p}");
        assert_eq!(s.patches[0], d.base.patches[0]);
    }
}
