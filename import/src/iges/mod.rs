//! IGES 5.3 import: trimmed NURBS surfaces to exact rational Bézier patches of their own
//! degree (or, for comparison, the paper's bicubic patches) with trim loops.
//!
//! - [`sections`]: the 80-column S/G/D/P/T records (LF, CRLF or bare records).
//! - [`params`]: free-format parameters, delimiters from the global section, Hollerith strings.
//! - [`model`]: directory entries (status, colour, 124 transform chains) and units.
//! - [`nurbs`]: entities 128 and 126, evaluation, Bézier extraction by knot insertion.
//! - [`convert`]: pieces to patches (exact rational pieces; bicubics by exact elevation, or by
//!   interpolation subdivided to the tolerance) and trim curves to segments.
//! - [`spline`]: entities 114 and 112, power-basis cubics converted to Bézier exactly.
//! - [`surface`]: the surfaces drawn: 128, 114, 122 (exact NURBS of its directrix), 120
//!   surfaces of revolution and 118 ruled surfaces (fitted to the tolerance).
//! - [`trim`]: entities 144/142 and 143/141 with 126, 112, 110, 100, 104, 106 and 102
//!   parameter-space curves.
//! - [`names`]: 406 names and 402 groups (the scene's parts).
//! - [`curve`]: model-space curves (126, 110 exactly; 100 and 102 too where trims project).
//!
//! Drawn: every 128, 114, 118, 120, 122, 143 and 144 that is neither blanked nor physically
//! dependent (subordinate switch 1 or 3), and the surfaces of 308 subfigures placed by 408
//! instances. Other entity types are skipped with one counted warning per type.
//!
//! Tolerance: [`Options::tolerance`] is relative to the diagonal of the bounding box of all
//! drawn surfaces' control points (default 1e-4); trim curves use the same relative value of
//! their surface's `(s, t)` domain diagonal. The conversion error is then measured against the
//! original NURBS on a 9 x 9 grid per output patch and reported as maximum and RMS.
//!
//! Over 600 lines because [`parse_iges`] is the pipeline in the order it runs (entities to
//! jobs, trims, conversion, the report), which reads best unbroken.

pub mod brep;
pub mod convert;
pub mod curve;
pub mod model;
pub mod names;
pub mod nurbs;
pub mod params;
pub mod project;
pub mod sections;
pub mod spline;
pub mod surface;
pub mod trim;

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;
use std::time::Instant;

use glam::{DAffine3, DVec3};
use renderer::material::bsdf::Bsdf;
use renderer::scene::{Material, Part, PatchOrigin, Scene, ScenePatch};
use renderer::trim::{PatchTrim, TrimSurface};

use crate::ImportError;
use crate::error::warning;
pub use convert::Conversion;
use convert::{ConvertStats, Converted};
use model::{Entry, Model};
use params::EntityError;
use surface::Surface;

#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Tolerance of what is fitted (bicubic conversion, ruled surfaces and surfaces of
    /// revolution, trim curves), relative to the model's bounding-box diagonal.
    pub tolerance: f64,
    pub conversion: Conversion,
}

impl Default for Options {
    fn default() -> Self {
        Self { tolerance: 1e-4, conversion: Conversion::Exact }
    }
}

/// What the import converted and how accurately.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Report {
    pub entities: usize,
    /// Surfaces drawn (128 and 120).
    pub nurbs_surfaces: usize,
    pub trimmed_surfaces: usize,
    pub trim_curves: usize,
    pub loops: usize,
    pub bezier_pieces: usize,
    pub exact_pieces: usize,
    pub approximated_pieces: usize,
    /// Approximated pieces that are polynomial of degree above 3: reduced to bicubics with a
    /// guaranteed bound (see [`convert`]), the largest of which is `max_reduction_bound`.
    pub reduced_pieces: usize,
    pub max_reduction_bound: f64,
    pub patches: usize,
    /// Output patches by degree in u and v and whether rational.
    pub patch_kinds: BTreeMap<(usize, usize, bool), usize>,
    pub trim_segments: usize,
    /// Entities not drawn because they are blanked.
    pub blanked: usize,
    /// Skipped entity types: count and first D line.
    pub skipped: BTreeMap<i32, (usize, usize)>,
    pub failed: usize,
    pub tolerance: f64,
    pub diagonal: f64,
    pub max_error: f64,
    pub rms_error: f64,
    /// Max trim-curve conversion error, relative to its surface's `(s, t)` domain diagonal.
    pub max_trim_error: f64,
    pub units: String,
    pub seconds: f64,
    /// "STEP" for a STEP file (empty: IGES).
    #[serde(default)]
    pub format: String,
    /// STEP: the file's schema (FILE_SCHEMA).
    #[serde(default)]
    pub schema: String,
    /// STEP: faces converted, by surface type.
    #[serde(default)]
    pub faces: usize,
    #[serde(default)]
    pub surface_types: BTreeMap<String, usize>,
    /// STEP: faces skipped by surface type.
    #[serde(default)]
    pub skipped_types: BTreeMap<String, usize>,
    /// STEP: instances of geometric entity types the reader does not read, by type.
    #[serde(default)]
    pub unsupported: BTreeMap<String, usize>,
    /// Parts (placed instances) and distinct colours (materials) made.
    #[serde(default)]
    pub parts: usize,
    #[serde(default)]
    pub colours: usize,
}

impl Report {
    /// `3x3: 120, 2x14 rational: 6` for the output patches.
    pub fn kinds_summary(&self) -> String {
        let v: Vec<String> = self
            .patch_kinds
            .iter()
            .map(|((m, n, r), k)| format!("{m}x{n}{}: {k}", if *r { " rational" } else { "" }))
            .collect();
        v.join(", ")
    }

    /// `type 114: 4, type 186: 2` for the skipped entity types (STEP: faces by surface type).
    pub fn skipped_summary(&self) -> String {
        let mut v: Vec<String> = self.skipped.iter().map(|(t, (n, _))| format!("type {t}: {n}")).collect();
        v.extend(self.skipped_types.iter().map(|(t, n)| format!("{t}: {n}")));
        v.extend(self.unsupported.iter().map(|(t, n)| format!("{n} x {t}")));
        if v.is_empty() { "none".into() } else { v.join(", ") }
    }

    /// `B-spline: 12, plane: 4` for a STEP file's faces.
    pub fn surface_summary(&self) -> String {
        let v: Vec<String> = self.surface_types.iter().map(|(t, n)| format!("{t}: {n}")).collect();
        if v.is_empty() { "none".into() } else { v.join(", ") }
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.format == "STEP" {
            write!(
                f,
                "STEP ({}): {} faces ({}), {} parts, {} colours, unit {}; ",
                self.schema,
                self.faces,
                self.surface_summary(),
                self.parts,
                self.colours,
                self.units
            )?;
        }
        write!(
            f,
            "{}: {} surfaces ({} trimmed, {} loops, {} 2D curves) -> {} Bezier pieces ({} exact, {} approximated, {} of them degree-reduced with bound {:.2e}) \
             -> {} patches ({}), {} trim segments; max error {:.3e} (RMS {:.3e}) at tolerance {:.3e} {} \
             (1e{:.1} of the diagonal {:.4}); trim curves max error {:.1e} of their domain; {} failed, {} blanked; {:.2} s",
            if self.format == "STEP" { "patches" } else { "IGES" },
            self.nurbs_surfaces,
            self.trimmed_surfaces,
            self.loops,
            self.trim_curves,
            self.bezier_pieces,
            self.exact_pieces,
            self.approximated_pieces,
            self.reduced_pieces,
            self.max_reduction_bound,
            self.patches,
            self.kinds_summary(),
            self.trim_segments,
            self.max_error,
            self.rms_error,
            self.tolerance,
            self.units,
            (self.tolerance / self.diagonal.max(1e-300)).log10(),
            self.diagonal,
            self.max_trim_error,
            self.failed,
            self.blanked,
            self.seconds
        )
    }
}

#[derive(Debug)]
pub struct IgesImport {
    pub scene: Scene,
    pub warnings: Vec<String>,
    pub report: Report,
}

pub fn load_iges(path: &Path, opts: &Options) -> Result<IgesImport, ImportError> {
    let bytes = crate::error::read_file(path)?;
    parse_iges(&bytes, path, opts)
}

/// A surface to draw: its 128, the 144 trimming it (if any), transform and colour.
struct Job<'a> {
    top: &'a Entry,
    /// The D sequence number of the surface a 144 trims (the top entry's own otherwise).
    surface_de: usize,
    surface: Surface,
    xf: DAffine3,
    colour: Option<DVec3>,
    name: String,
}

fn job<'a>(model: &'a Model, e: &'a Entry) -> Result<Job<'a>, EntityError> {
    let (surf_entry, xf) = if matches!(e.etype, 143 | 144 | 510) {
        let p = model.params(e)?;
        let at = if e.etype == 143 { 2 } else { 1 };
        let s = model.entry(p.int(at)?, p.line(at))?;
        (s, model.transform(e)? * model.transform(s)?)
    } else {
        (e, model.transform(e)?)
    };
    // A plane a 144 trims spans the 144's model-space trim curves.
    let mut extent = Vec::new();
    if surf_entry.etype == 108 && e.etype == 144 {
        let p = model.params(e)?;
        let curves = (p.int(2)? != 0).then_some(4).into_iter().chain((0..p.count(3, 1 << 20)?).map(|k| 5 + k));
        for at in curves {
            let c = model.entry(p.int(at)?, p.line(at))?;
            let q = model.params(c)?;
            extent.extend(curve::model_curve_points(model, q.int(4)?, q.line(4))?);
        }
    }
    let surface = Surface::read(model, surf_entry, &extent)?;
    let colour = match model.colour(e)? {
        Some(c) => Some(c),
        None => model.colour(surf_entry)?,
    };
    let mut name = names::entity_name(model, e);
    if name.is_empty() && surf_entry.de != e.de {
        name = names::entity_name(model, surf_entry);
    }
    Ok(Job { top: e, surface_de: surf_entry.de, surface, xf, colour, name })
}

/// The scene's parts: the file's 402 groups of drawn surfaces; the rest by level when it
/// uses several, else one part named after the file.
fn parts(model: &Model, jobs: &[Job], origins: &[PatchOrigin], path: &Path) -> Vec<Part> {
    let mut parts = Vec::new();
    let mut grouped = vec![false; jobs.len()];
    for g in names::groups(model) {
        let members: Vec<usize> = (jobs.iter().enumerate())
            .filter(|(_, j)| g.members.contains(&j.top.de) || g.members.contains(&j.surface_de))
            .map(|(k, _)| k)
            .collect();
        if members.is_empty() {
            continue;
        }
        members.iter().for_each(|&k| grouped[k] = true);
        parts.push(Part {
            name: g.name,
            patches: members.iter().map(|&k| origins[k].patches.clone()).collect(),
            ..Part::default()
        });
    }
    let rest: Vec<usize> = (0..jobs.len()).filter(|&k| !grouped[k]).collect();
    let mut levels: Vec<i64> = rest.iter().map(|&k| jobs[k].top.level).collect();
    levels.sort_unstable();
    levels.dedup();
    let stem = path.file_stem().map_or_else(|| "model".to_string(), |s| s.to_string_lossy().into_owned());
    for &level in &levels {
        let name = if levels.len() == 1 { stem.clone() } else { format!("{stem} level {level}") };
        let patches =
            rest.iter().filter(|&&k| jobs[k].top.level == level).map(|&k| origins[k].patches.clone()).collect();
        parts.push(Part { name, patches, ..Part::default() });
    }
    parts
}

/// Sums of squared sample errors over a conversion, for its RMS.
#[derive(Default)]
pub(crate) struct ErrorSums {
    sum_sq: f64,
    samples: usize,
}

impl ErrorSums {
    pub(crate) fn rms(&self) -> f64 {
        if self.samples > 0 { (self.sum_sq / self.samples as f64).sqrt() } else { 0.0 }
    }
}

/// The material of a file colour: one per distinct colour (`prefix rgb R G B`), 0 for none.
pub(crate) fn colour_material(
    scene: &mut Scene,
    colours: &mut Vec<(DVec3, u32)>,
    c: Option<DVec3>,
    prefix: &str,
) -> u32 {
    match c {
        None => 0,
        Some(c) => match colours.iter().find(|(k, _)| *k == c) {
            Some(&(_, m)) => m,
            None => {
                let m = scene.shading.materials.len() as u32;
                let name = format!("{prefix} rgb {:.2} {:.2} {:.2}", c.x, c.y, c.z);
                scene.shading.materials.push(Material {
                    name,
                    bsdf: Bsdf::default().map_diffuse(|_| c),
                    texture: None,
                });
                colours.push((c, m));
                m
            }
        },
    }
}

/// One surface for [`emit_surface`], from an IGES entity or a STEP face.
pub(crate) struct SurfaceJob<'a> {
    pub surface: &'a Surface,
    /// Its placement in the model.
    pub xf: DAffine3,
    pub material: u32,
    /// How messages name it: `144 at D 7`, `#12 ADVANCED_FACE`.
    pub label: String,
    /// The line messages point at.
    pub line: usize,
    /// The IGES entity read (for messages about what it points to).
    pub within: Option<(i32, usize)>,
    /// [`PatchOrigin::entity`] and [`PatchOrigin::de_line`].
    pub entity: i32,
    pub number: usize,
    pub name: String,
}

/// Converts one surface and its trims (if any) into the scene's patches, trims and origin,
/// measuring its error against the source surface, and counts it in the report.
#[allow(clippy::too_many_arguments)]
pub(crate) fn emit_surface(
    scene: &mut Scene,
    report: &mut Report,
    acc: &mut ErrorSums,
    warn: &mut dyn FnMut(usize, &str),
    j: &SurfaceJob,
    trims: Option<Result<trim::Trims, EntityError>>,
    conversion: Conversion,
    path: &Path,
) {
    // The tolerance applies in model space; convert in the surface's own space, where a
    // distance is at most `scale` times smaller.
    let scale = stretch(j.xf.matrix3).max(1e-300);
    let mut out: Vec<Converted> = Vec::new();
    let mut stats = ConvertStats::default();
    // A surface that cannot be traced keeps its (empty) place: origins follow the jobs.
    let pieces = j.surface.to_patches(conversion, report.tolerance / scale, &mut out, &mut stats);
    let pieces = pieces.unwrap_or_else(|msg| {
        report.failed += 1;
        warn(j.line, &format!("{} skipped: {msg}", j.label));
        out.clear();
        0
    });
    if stats.unmet > 0 {
        let msg = format!(
            "{}: {} bicubic patches miss the tolerance {:.3e} {} (largest degree-reduction bound {:.3e}): \
             the request cannot be met at the depth limit; the exact conversion has no such error",
            j.label,
            stats.unmet,
            report.tolerance,
            report.units,
            stats.max_bound * scale
        );
        warn(j.line, &msg);
    }
    report.bezier_pieces += pieces;
    report.exact_pieces += stats.exact_pieces;
    report.approximated_pieces += stats.approximated_pieces;
    report.reduced_pieces += stats.reduced_pieces;
    report.max_reduction_bound = report.max_reduction_bound.max(stats.max_bound * scale);
    report.nurbs_surfaces += 1;
    let surface_index = scene.trim_surfaces.len() as u32;
    let first_patch = scene.patches.len() as u32;
    let mut surface_error: f64 = 0.0;
    let mut trimmed = false;
    if let Some(t) = trims {
        match t {
            Ok(t) => {
                for (line, msg) in &t.warnings {
                    warn(*line, &format!("{}: {msg}", j.label));
                }
                if t.projected > 0 {
                    let msg = format!(
                        "{}: {} trim curves projected from model space onto the surface (largest distance {:.2e} {})",
                        j.label, t.projected, t.max_projection_distance, report.units
                    );
                    warn(j.line, &msg);
                }
                report.trimmed_surfaces += 1;
                report.trim_curves += t.curves;
                let domain = j.surface.domain();
                let d = ((domain[0][1] - domain[0][0]).powi(2) + (domain[1][1] - domain[1][0]).powi(2)).sqrt();
                report.max_trim_error = report.max_trim_error.max(t.max_error / d.max(1e-300));
                report.loops += t.loops.len();
                let ts = TrimSurface { loops: t.loops };
                report.trim_segments += ts.segment_count();
                scene.geometry_mut().trim_surfaces.push(ts);
                trimmed = true;
            }
            Err(err) => warn(err.line, &format!("{}: trims left out: {}", j.label, err.text_within(j.within))),
        }
    }
    for c in out {
        for b in 0..9 {
            for a in 0..9 {
                let (u, v) = (a as f64 / 8.0, b as f64 / 8.0);
                let st = c.st(u, v);
                let e = (j.xf.transform_point3(c.patch.eval(u, v)) - j.xf.transform_point3(j.surface.eval(st.x, st.y)))
                    .length();
                surface_error = surface_error.max(e);
                acc.sum_sq += e * e;
                acc.samples += 1;
            }
        }
        let patch = c.patch.map_points(|p| j.xf.transform_point3(p));
        let [m, n] = patch.degree();
        *report.patch_kinds.entry((m, n, patch.is_rational())).or_insert(0) += 1;
        if trimmed {
            let index = scene.patches.len() as u32;
            scene.geometry_mut().patch_trims.push(PatchTrim {
                patch: index,
                surface: surface_index,
                s: c.s,
                t: c.t,
                angular: c.angular,
            });
        }
        scene.geometry_mut().patches.push(ScenePatch { patch, material: j.material });
    }
    report.max_error = report.max_error.max(surface_error);
    let (degree, rational) = j.surface.degree();
    let end = scene.patches.len() as u32;
    scene.geometry_mut().origins.push(PatchOrigin {
        patches: first_patch..end,
        file: path.display().to_string(),
        entity: j.entity,
        de_line: j.number,
        name: j.name.clone(),
        degree,
        rational,
        pieces: pieces as u32,
        approximated: stats.approximated_pieces > 0,
        max_error: surface_error,
    });
}

/// Whether the loops bound the surface (not just its domain rectangle).
fn n1_explicit(t: &trim::Trims) -> bool {
    !t.loops.is_empty() && !t.domain_outer
}

/// The largest factor by which `m` stretches a distance (its spectral norm, by power
/// iteration on `m^T m`, rounded up a little).
fn stretch(m: glam::DMat3) -> f64 {
    let g = m.transpose() * m;
    let mut v = DVec3::new(1.0, 0.7, 0.3);
    for _ in 0..64 {
        let w = g * v;
        let n = w.length();
        if n == 0.0 || !n.is_finite() {
            return n;
        }
        v = w / n;
    }
    (g * v).length().sqrt() * (1.0 + 1e-9)
}

/// Surfaces drawn on their own (when neither blanked nor physically dependent).
const DRAWN: [i32; 8] = [108, 114, 118, 120, 122, 128, 143, 144];

/// A 408 singular subfigure instance: the surfaces of its 308 definition (and of nested
/// instances), each with the instance's placement `T(408) * translate(X, Y, Z) * scale(S)`.
fn instance_members<'a>(
    model: &'a Model,
    e: &'a Entry,
    outer: DAffine3,
    depth: usize,
    out: &mut Vec<(&'a Entry, DAffine3)>,
) -> Result<(), EntityError> {
    if depth > 16 {
        return Err(EntityError::new(e.line, "subfigure instances nested deeper than 16 (cyclic?)"));
    }
    let p = model.params(e)?;
    let def = model.entry(p.int(1)?, p.line(1))?;
    if def.etype != 308 {
        return Err(EntityError::new(e.line, format!("408 names D {}, entity type {}, not 308", def.de, def.etype)));
    }
    let place = DVec3::new(p.real_or(2, 0.0)?, p.real_or(3, 0.0)?, p.real_or(4, 0.0)?);
    let scale = p.real_or(5, 1.0)?;
    let scale = if scale == 0.0 { 1.0 } else { scale };
    let xf =
        outer * model.transform(e)? * DAffine3::from_translation(place) * DAffine3::from_scale(DVec3::splat(scale));
    model::check_placement(&xf, e.line)?;
    let q = model.params(def)?;
    for k in 0..q.count(3, 1 << 20)? {
        let m = model.entry(q.int(4 + k)?, q.line(4 + k))?;
        if m.etype == 408 {
            instance_members(model, m, xf, depth + 1, out)?;
        } else if DRAWN.contains(&m.etype) && m.status.blank != 1 {
            out.push((m, xf));
        }
    }
    Ok(())
}

/// The boxes (of surfaces) lying farther than [`FAR`] times the model's usual extent from its
/// median, which would otherwise set its diagonal and with it every tolerance (one surface
/// moved to 1e14 coarsened the whole model): the usual extent is the 80th percentile of the
/// boxes' reach (the distance of a box's centre from the median centre plus its half
/// diagonal). Needs three boxes at least: with fewer there is no "rest".
fn far_from_the_rest(boxes: &[(DVec3, DVec3)]) -> Vec<usize> {
    const FAR: f64 = 1000.0;
    if boxes.len() < 3 {
        return Vec::new();
    }
    let centres: Vec<DVec3> = boxes.iter().map(|(l, h)| 0.5 * (*l + *h)).collect();
    let median = |axis: usize| {
        let mut v: Vec<f64> = centres.iter().map(|c| c[axis]).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let m = DVec3::new(median(0), median(1), median(2));
    let reach: Vec<f64> =
        boxes.iter().zip(&centres).map(|((l, h), c)| (*c - m).length() + 0.5 * (*h - *l).length()).collect();
    let mut sorted = reach.clone();
    sorted.sort_by(f64::total_cmp);
    let usual = sorted[(sorted.len() - 1) * 4 / 5];
    if !(usual > 0.0 && usual.is_finite()) {
        return Vec::new();
    }
    (0..boxes.len()).filter(|&k| reach[k].is_finite() && reach[k] > FAR * usual).collect()
}

/// Entity types read as part of others or carrying no geometry: no warning.
const QUIET: [i32; 20] =
    [0, 100, 102, 104, 106, 110, 112, 116, 124, 126, 141, 142, 308, 314, 402, 406, 502, 504, 508, 510];

pub fn parse_iges(bytes: &[u8], path: &Path, opts: &Options) -> Result<IgesImport, ImportError> {
    parse_iges_with(bytes, path, opts, &crate::progress::Progress::default())
}

/// [`parse_iges`], saying what it does in `progress` (parsing, then each surface converted).
pub fn parse_iges_with(
    bytes: &[u8],
    path: &Path,
    opts: &Options,
    progress: &crate::progress::Progress,
) -> Result<IgesImport, ImportError> {
    let start = Instant::now();
    progress.stage("parsing IGES", 0);
    let model = Model::parse(bytes, path)?;
    let mut warnings: Vec<String> = Vec::new();
    let mut warn = |line: usize, msg: &str| warnings.push(warning(path, Some(line), msg));
    for (line, msg) in model.notes.iter().take(5) {
        warn(*line, msg);
    }
    let mut report = Report { entities: model.entries.len(), units: model.global.units.clone(), ..Report::default() };
    let mut candidates: Vec<(&Entry, DAffine3)> = Vec::new();
    for e in &model.entries {
        let drawn = DRAWN.contains(&e.etype) || matches!(e.etype, 186 | 408 | 514);
        if !drawn {
            if !QUIET.contains(&e.etype) && e.status.subordinate & 1 == 0 {
                report.skipped.entry(e.etype).or_insert((0, e.line)).0 += 1;
            }
            continue;
        }
        if e.status.subordinate & 1 != 0 {
            continue;
        }
        if e.status.blank == 1 {
            report.blanked += 1;
            continue;
        }
        if matches!(e.etype, 186 | 514) {
            match brep::faces(&model, e) {
                Ok(faces) => {
                    candidates.extend(faces.into_iter().map(|f| (f, model.transform(e).unwrap_or(DAffine3::IDENTITY))))
                }
                Err(err) => {
                    report.failed += 1;
                    warn(
                        err.line,
                        &format!("{} at D {} skipped: {}", e.etype, e.de, err.text_within(Some((e.etype, e.de)))),
                    );
                }
            }
            continue;
        }
        if e.etype != 408 {
            candidates.push((e, DAffine3::IDENTITY));
            continue;
        }
        if let Err(err) = instance_members(&model, e, DAffine3::IDENTITY, 0, &mut candidates) {
            report.failed += 1;
            warn(err.line, &format!("408 at D {} skipped: {}", e.de, err.text_within(Some((408, e.de)))));
        }
    }
    let mut jobs = Vec::new();
    for (e, pre) in candidates {
        match job(&model, e) {
            Ok(mut j) => {
                j.xf = pre * j.xf;
                jobs.push(j);
            }
            Err(err) => {
                report.failed += 1;
                warn(
                    err.line,
                    &format!("{} at D {} skipped: {}", e.etype, e.de, err.text_within(Some((e.etype, e.de)))),
                );
            }
        }
    }
    for (t, (n, line)) in &report.skipped {
        warn(*line, &format!("skipped {n} entities of type {t} (not supported yet); the first is here"));
    }
    // Trim loops first: their tolerance is relative to the surface's own (s, t) domain, and
    // the model's extent is measured on them (an untrimmed plane's control points may be huge).
    let trims: Vec<Option<Result<trim::Trims, EntityError>>> = jobs
        .iter()
        .map(|j| {
            let bounded_plane = j.top.etype == 108 && model.params(j.top).and_then(|p| p.int(5)).is_ok_and(|b| b != 0);
            (matches!(j.top.etype, 143 | 144 | 510) || bounded_plane).then(|| {
                let domain = j.surface.domain();
                let d = ((domain[0][1] - domain[0][0]).powi(2) + (domain[1][1] - domain[1][0]).powi(2)).sqrt();
                let to_surface = model
                    .entry(j.surface_de as i64, j.top.line)
                    .and_then(|s| model.transform(s))
                    .map_or(DAffine3::IDENTITY, |xf| xf.inverse());
                match j.top.etype {
                    143 => trim::bounded_loops(&model, j.top, domain, opts.tolerance * d),
                    510 => brep::face_loops(&model, j.top, &j.surface, to_surface, opts.tolerance * d),
                    108 => trim::plane_loop(&model, j.top, &j.surface, to_surface, opts.tolerance * d),
                    _ => trim::trim_loops(&model, j.top, domain, opts.tolerance * d, Some((&j.surface, to_surface))),
                }
            })
        })
        .collect();
    let boxes: Vec<(DVec3, DVec3)> = jobs
        .iter()
        .zip(&trims)
        .map(|(j, t)| {
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            let mut add = |p: DVec3| (lo, hi) = (lo.min(p), hi.max(p));
            match t {
                Some(Ok(t)) if n1_explicit(t) => {
                    for seg in t.loops.iter().flat_map(|l| &l.segments) {
                        for x in [0.0, 0.5] {
                            let q = seg.eval(x);
                            add(j.xf.transform_point3(j.surface.eval(q.x, q.y)));
                        }
                    }
                }
                _ => j.surface.hull_points().into_iter().for_each(|p| add(j.xf.transform_point3(p))),
            }
            (lo, hi)
        })
        .collect();
    let far = far_from_the_rest(&boxes);
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for (k, (l, h)) in boxes.iter().enumerate() {
        if !far.contains(&k) {
            (lo, hi) = (lo.min(*l), hi.max(*h));
        }
    }
    let rest = (hi - lo).length();
    for &k in far.iter().take(5) {
        let (j, (l, h)) = (&jobs[k], boxes[k]);
        let distance = (0.5 * (l + h) - 0.5 * (lo + hi)).length();
        warn(
            j.top.line,
            &format!(
                "{} at D {} lies {distance:.3e} from the rest of the model (diagonal {rest:.4}): the tolerance follows the rest",
                j.top.etype, j.top.de
            ),
        );
    }
    if far.len() > 5 {
        warn(jobs[far[5]].top.line, &format!("{} more surfaces lie far from the rest of the model", far.len() - 5));
    }
    report.diagonal = if jobs.is_empty() { 0.0 } else { rest };
    report.tolerance = opts.tolerance * report.diagonal;
    let mut scene = Scene::default();
    let mut colours: Vec<(DVec3, u32)> = Vec::new();
    let mut acc = ErrorSums::default();
    progress.stage("converting surfaces", jobs.len());
    for (k, (j, trims)) in jobs.iter().zip(trims).enumerate() {
        progress.step(k);
        let material = colour_material(&mut scene, &mut colours, j.colour, "iges");
        let job = SurfaceJob {
            surface: &j.surface,
            xf: j.xf,
            material,
            label: format!("{} at D {}", j.top.etype, j.top.de),
            line: j.top.line,
            within: Some((j.top.etype, j.top.de)),
            entity: j.top.etype,
            number: j.top.de,
            name: j.name.clone(),
        };
        emit_surface(&mut scene, &mut report, &mut acc, &mut warn, &job, trims, opts.conversion, path);
    }
    scene.geometry_mut().parts = parts(&model, &jobs, &scene.origins, path);
    report.patches = scene.patches.len();
    report.rms_error = acc.rms();
    report.seconds = start.elapsed().as_secs_f64();
    Ok(IgesImport { scene, warnings, report })
}
