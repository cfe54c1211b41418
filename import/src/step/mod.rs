//! STEP import (ISO 10303-21 files of AP203, AP214 and AP242): B-rep faces to the same exact
//! rational patches and trims as IGES, with the assembly's placed instances as parts, product
//! names and colours.
//!
//! - [`part21`]: the exchange structure (our own reader: see the README for why).
//! - [`entity`]: checked access to instances and their arguments.
//! - [`geometry`]: curves and surfaces.
//! - [`topology`]: faces, loops and edges to trim loops.
//!
//! What is drawn: the faces of every `MANIFOLD_SOLID_BREP`, `BREP_WITH_VOIDS`,
//! `SHELL_BASED_SURFACE_MODEL`, `FACE_BASED_SURFACE_MODEL`, `OPEN_SHELL`/`CLOSED_SHELL` or face
//! item of a shape representation, once per placement of that representation in the assembly:
//! `REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION` (an `ITEM_DEFINED_TRANSFORMATION`, as
//! `CONTEXT_DEPENDENT_SHAPE_REPRESENTATION` uses for each `NEXT_ASSEMBLY_USAGE_OCCURRENCE`)
//! places a child representation in its parent; relationships without a transformation join
//! two representations of one shape. Each placed instance is a part, named after its product
//! (`PRODUCT` through `SHAPE_DEFINITION_REPRESENTATION`), or its occurrence. Colours: the
//! `COLOUR_RGB` (or pre-defined colour) of a `STYLED_ITEM`'s surface style, on a face, its
//! shell or its solid. Units: the length unit (SI with prefix, or conversion-based such as
//! the inch) is reported, the geometry kept in it; plane angles in degrees are converted.

pub mod entity;
pub mod geometry;
pub mod known;
pub mod part21;
pub mod topology;

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::Path;
use std::time::Instant;

use glam::{DAffine3, DVec3};
use renderer::scene::{Part, Scene};

use crate::ImportError;
use crate::error::warning;
use crate::iges::params::{EntityError, R};
use crate::iges::{ErrorSums, Options, Report, SurfaceJob, colour_material, emit_surface};
use entity::{Ent, Model, real_of};
use part21::{Exchange, Value};

/// [`renderer::scene::PatchOrigin::entity`] of a STEP face (its `de_line` is the `#N`).
pub const ADVANCED_FACE: i32 = renderer::scene::STEP_ADVANCED_FACE;
pub const FACE_SURFACE: i32 = renderer::scene::STEP_FACE_SURFACE;

#[derive(Debug)]
pub struct StepImport {
    pub scene: Scene,
    pub warnings: Vec<String>,
    pub report: Report,
}

pub fn load_step(path: &Path, opts: &Options) -> Result<StepImport, ImportError> {
    let bytes = crate::error::read_file(path)?;
    parse_step(&bytes, path, opts)
}

pub fn parse_step(bytes: &[u8], path: &Path, opts: &Options) -> Result<StepImport, ImportError> {
    parse_step_with(bytes, path, opts, &crate::progress::Progress::default())
}

/// The largest decompressed STEP file (as [`crate::error::MAX_FILE_BYTES`] for a plain one).
const MAX_UNPACKED: u64 = crate::error::MAX_FILE_BYTES;

/// A gzip-compressed file's content, at most [`MAX_UNPACKED`] bytes.
fn gunzip(bytes: &[u8]) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let mut out = Vec::new();
    let mut d = flate2::read::MultiGzDecoder::new(bytes).take(MAX_UNPACKED + 1);
    d.read_to_end(&mut out).map_err(|e| format!("gzip data: {e}"))?;
    if out.len() as u64 > MAX_UNPACKED {
        return Err(format!("decompresses to more than {MAX_UNPACKED} bytes"));
    }
    Ok(out)
}

/// The length unit's name and radians per plane-angle unit, from the first
/// GLOBAL_UNIT_ASSIGNED_CONTEXT.
fn units(x: &Exchange) -> (String, f64) {
    let (mut length, mut angle) = (String::from("unknown unit"), 1.0);
    let Some(ctx) = x.instances.iter().find(|i| i.is("GLOBAL_UNIT_ASSIGNED_CONTEXT")) else { return (length, angle) };
    let Some(Value::List(units)) = ctx.part("GLOBAL_UNIT_ASSIGNED_CONTEXT").and_then(|r| r.args.first()) else {
        return (length, angle);
    };
    for u in units {
        let Value::Ref(id) = u else { continue };
        let Some(inst) = x.get(*id) else { continue };
        let name = if let Some(si) = inst.part("SI_UNIT") {
            let prefix = match si.args.first() {
                Some(Value::Enum(p)) => p.as_str(),
                _ => "",
            };
            let unit = match si.args.get(1) {
                Some(Value::Enum(p)) => p.as_str(),
                _ => "",
            };
            let p = match prefix {
                "MILLI" => "m",
                "CENTI" => "c",
                "DECI" => "d",
                "KILO" => "k",
                "MICRO" => "u",
                "NANO" => "n",
                _ => "",
            };
            let u = match unit {
                "METRE" => "m",
                "RADIAN" => "rad",
                other => other,
            };
            format!("{p}{u}")
        } else if let Some(cb) = inst.part("CONVERSION_BASED_UNIT") {
            if inst.is("PLANE_ANGLE_UNIT") {
                // The factor: the measure's value (in radians).
                if let Some(Value::Ref(m)) = cb.args.get(1)
                    && let Some(v) =
                        x.get(*m).and_then(|m| m.records.first()).and_then(|r| r.args.first()).and_then(real_of)
                    && v > 0.0
                    && v.is_finite()
                {
                    angle = v;
                }
            }
            match cb.args.first() {
                Some(Value::Str(s)) => s.to_ascii_lowercase(),
                _ => String::new(),
            }
        } else {
            continue;
        };
        if inst.is("LENGTH_UNIT") {
            length = name;
        }
    }
    (length, angle)
}

/// Relationships between shape representations.
struct Links {
    /// (child, parent, child-to-parent transform).
    placed: Vec<(u64, u64, DAffine3)>,
    /// Representations of one shape (no transformation).
    same: Vec<(u64, u64)>,
}

fn links(m: &Model, warn: &mut dyn FnMut(usize, String)) -> Links {
    let mut l = Links { placed: Vec::new(), same: Vec::new() };
    for inst in &m.x.instances {
        let Some(rec) = inst.part("REPRESENTATION_RELATIONSHIP") else { continue };
        let e = Ent { inst, rec };
        let (Ok(r1), Ok(r2)) = (e.reference(2), e.reference(3)) else {
            warn(inst.line, format!("#{} REPRESENTATION_RELATIONSHIP without its two representations", inst.id));
            continue;
        };
        match inst.part("REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION") {
            Some(t) => {
                let te = Ent { inst, rec: t };
                let xf = te.reference(0).and_then(|t| {
                    let it = m.ent(t, inst.line, "ITEM_DEFINED_TRANSFORMATION")?;
                    let (a, b) = (m.frame(it.reference(2)?, it.line())?, m.frame(it.reference(3)?, it.line())?);
                    Ok(b.affine() * a.affine().inverse())
                });
                match xf {
                    Ok(xf) if xf.is_finite() => l.placed.push((r1, r2, xf)),
                    Ok(_) => warn(inst.line, format!("#{}: a placement that is not finite; left out", inst.id)),
                    Err(err) => warn(err.line, format!("{}; the placement is left out", err.text())),
                }
            }
            None => l.same.push((r1, r2)),
        }
    }
    l
}

/// One placed instance of a shape: its geometric items, placement and name.
struct Placed {
    items: Vec<u64>,
    xf: DAffine3,
    name: String,
}

/// The name of the product a representation shapes, through SHAPE_DEFINITION_REPRESENTATION.
fn product_names(m: &Model) -> HashMap<u64, String> {
    let mut out = HashMap::new();
    for inst in &m.x.instances {
        let Some(rec) = inst.part("SHAPE_DEFINITION_REPRESENTATION") else { continue };
        let e = Ent { inst, rec };
        let name = (|| -> R<String> {
            let pds = m.ent(e.reference(0)?, e.line(), "PRODUCT_DEFINITION_SHAPE")?;
            let pd = m.ent(pds.reference(2)?, pds.line(), "PRODUCT_DEFINITION")?;
            let pdf = m.any(pd.reference(2)?, pd.line())?;
            let p = m.ent(pdf.reference(2)?, pdf.line(), "PRODUCT")?;
            Ok(if p.text(1).trim().is_empty() { p.text(0).to_string() } else { p.text(1).to_string() })
        })();
        if let (Ok(name), Ok(rep)) = (name, e.reference(1)) {
            out.insert(rep, name);
        }
    }
    out
}

/// A representation's items (its second argument).
fn rep_items(inst: &part21::Instance) -> Option<&[Value]> {
    inst.records.iter().find_map(|rec| match rec.args.get(1) {
        Some(Value::List(l)) if rec.name.ends_with("REPRESENTATION") => Some(&l[..]),
        _ => None,
    })
}

/// A MAPPED_ITEM's representation and the transform placing it: `target * origin^-1`.
fn mapped(m: &Model, mi: Ent) -> R<(u64, DAffine3)> {
    let map = m.ent(mi.reference(1)?, mi.line(), "REPRESENTATION_MAP")?;
    let origin = m.frame(map.reference(0)?, map.line())?;
    let target = m.frame(mi.reference(2)?, mi.line())?;
    let xf = target.affine() * origin.affine().inverse();
    if !xf.is_finite() {
        return Err(mi.err("a placement that is not finite"));
    }
    Ok((map.reference(1)?, xf))
}

/// The most placed instances read (a file that places a shape twice in a shape placed twice,
/// 32 levels deep, would otherwise ask for 2^32).
const MAX_PLACEMENTS: usize = 100_000;

/// Every placed instance of every shape representation with geometry, from the roots down.
fn placements(m: &Model, warn: &mut dyn FnMut(usize, String)) -> Vec<Placed> {
    let l = links(m, warn);
    let names = product_names(m);
    // Groups of representations of one shape (union-find over `same`).
    let mut parent: HashMap<u64, u64> = HashMap::new();
    fn find(p: &mut HashMap<u64, u64>, x: u64) -> u64 {
        let mut r = x;
        let mut steps = 0;
        while let Some(&q) = p.get(&r) {
            if q == r || steps > 1 << 20 {
                break;
            }
            r = q;
            steps += 1;
        }
        p.insert(x, r);
        r
    }
    for &(a, b) in &l.same {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra != rb {
            parent.insert(ra, rb);
        }
    }
    let reps: Vec<u64> = m
        .x
        .instances
        .iter()
        .filter(|i| i.records.iter().any(|r| r.name.ends_with("SHAPE_REPRESENTATION") || r.name == "REPRESENTATION"))
        .map(|i| i.id)
        .collect();
    let mut members: HashMap<u64, Vec<u64>> = HashMap::new();
    for &r in &reps {
        let g = find(&mut parent, r);
        members.entry(g).or_default().push(r);
    }
    let mut children: HashMap<u64, Vec<(u64, DAffine3)>> = HashMap::new();
    let mut is_child: HashSet<u64> = HashSet::new();
    for &(c, p, xf) in &l.placed {
        let (gc, gp) = (find(&mut parent, c), find(&mut parent, p));
        children.entry(gp).or_default().push((gc, xf));
        is_child.insert(gc);
    }
    // ISO 10303-43 mapped items: an item of one representation placing another (the
    // REPRESENTATION_MAP's representation, moved from its origin placement to the item's
    // target placement), as a relationship with a transformation does.
    for &r in &reps {
        let Some(list) = m.x.get(r).and_then(rep_items) else { continue };
        for v in list {
            let Value::Ref(i) = v else { continue };
            let Some((mi, rec)) = m.x.get(*i).and_then(|mi| Some((mi, mi.part("MAPPED_ITEM")?))) else { continue };
            match mapped(m, Ent { inst: mi, rec }) {
                Ok((child, xf)) => {
                    let (gc, gp) = (find(&mut parent, child), find(&mut parent, r));
                    children.entry(gp).or_default().push((gc, xf));
                    is_child.insert(gc);
                }
                Err(err) => warn(err.line, format!("{}; the mapped item is left out", err.text())),
            }
        }
    }
    let solid = |id: u64| {
        m.x.get(id).is_some_and(|i| {
            i.records.iter().any(|r| {
                matches!(
                    r.name.as_str(),
                    "MANIFOLD_SOLID_BREP"
                        | "BREP_WITH_VOIDS"
                        | "FACETED_BREP"
                        | "SHELL_BASED_SURFACE_MODEL"
                        | "FACE_BASED_SURFACE_MODEL"
                        | "OPEN_SHELL"
                        | "CLOSED_SHELL"
                        | "ADVANCED_FACE"
                        | "FACE_SURFACE"
                )
            })
        })
    };
    let mut groups: Vec<u64> = members.keys().copied().collect();
    groups.sort_unstable();
    let mut out = Vec::new();
    let mut stack: Vec<(u64, DAffine3, usize, String)> =
        groups.iter().filter(|g| !is_child.contains(g)).map(|&g| (g, DAffine3::IDENTITY, 0, String::new())).collect();
    stack.reverse();
    let mut visited = 0usize;
    while let Some((g, xf, depth, _)) = stack.pop() {
        visited += 1;
        if visited > MAX_PLACEMENTS {
            let line = m.x.get(g).map_or(1, |i| i.line);
            warn(line, format!("more than {MAX_PLACEMENTS} placed instances; the rest are left out"));
            break;
        }
        if depth > 32 {
            warn(
                m.x.get(g).map_or(1, |i| i.line),
                format!("#{g}: assembly nested deeper than 32 (cyclic?); cut there"),
            );
            continue;
        }
        let reps = members.get(&g).cloned().unwrap_or_default();
        let mut items = Vec::new();
        let mut name = String::new();
        for r in &reps {
            if let Some(list) = m.x.get(*r).and_then(rep_items) {
                items.extend(
                    list.iter()
                        .filter_map(|v| if let Value::Ref(i) = v { Some(*i) } else { None })
                        .filter(|&i| solid(i)),
                );
            }
            if name.is_empty()
                && let Some(n) = names.get(r)
            {
                name = n.clone();
            }
        }
        if !items.is_empty() {
            out.push(Placed { items, xf, name });
        }
        if let Some(ch) = children.get(&g) {
            for (c, cxf) in ch.iter().rev() {
                stack.push((*c, xf * *cxf, depth + 1, String::new()));
            }
        }
    }
    out
}

/// The faces of a geometric item, each with the shells and item it lies in.
fn faces_of(m: &Model, item: u64, depth: usize, within: &mut Vec<u64>, out: &mut Vec<(u64, Vec<u64>)>) -> R<()> {
    let inst = m.inst(item, 1)?;
    if depth > 8 {
        return Err(EntityError::new(inst.line, format!("#{item}: shells nested deeper than 8 (cyclic?)")));
    }
    within.push(item);
    let rec = inst.records.first().ok_or_else(|| EntityError::new(inst.line, "an empty instance"))?;
    let e = Ent { inst, rec };
    let result = (|| {
        match rec.name.as_str() {
            "ADVANCED_FACE" | "FACE_SURFACE" => out.push((item, within.clone())),
            "MANIFOLD_SOLID_BREP" | "FACETED_BREP" => faces_of(m, e.reference(1)?, depth + 1, within, out)?,
            "BREP_WITH_VOIDS" => {
                faces_of(m, e.reference(1)?, depth + 1, within, out)?;
                for v in e.refs(2)? {
                    faces_of(m, v, depth + 1, within, out)?;
                }
            }
            "SHELL_BASED_SURFACE_MODEL"
            | "FACE_BASED_SURFACE_MODEL"
            | "OPEN_SHELL"
            | "CLOSED_SHELL"
            | "CONNECTED_FACE_SET" => {
                for s in e.refs(1)? {
                    faces_of(m, s, depth + 1, within, out)?;
                }
            }
            "ORIENTED_CLOSED_SHELL" | "ORIENTED_OPEN_SHELL" => faces_of(m, e.reference(2)?, depth + 1, within, out)?,
            _ => {
                // Complex forms (BREP_WITH_VOIDS inside a MANIFOLD_SOLID_BREP, say).
                if let Some(r) = inst.part("MANIFOLD_SOLID_BREP") {
                    let e = Ent { inst, rec: r };
                    faces_of(m, e.reference(1)?, depth + 1, within, out)?;
                } else {
                    return Err(e.err("not a shell or face this importer reads"));
                }
            }
        }
        Ok(())
    })();
    within.pop();
    result
}

const PREDEFINED: [(&str, [f64; 3]); 8] = [
    ("red", [1.0, 0.0, 0.0]),
    ("green", [0.0, 1.0, 0.0]),
    ("blue", [0.0, 0.0, 1.0]),
    ("yellow", [1.0, 1.0, 0.0]),
    ("magenta", [1.0, 0.0, 1.0]),
    ("cyan", [0.0, 1.0, 1.0]),
    ("black", [0.0, 0.0, 0.0]),
    ("white", [1.0, 1.0, 1.0]),
];

/// The surface colour a style reaches (curve and point styles are not followed).
fn style_colour(m: &Model, id: u64, depth: usize, seen: &mut HashSet<u64>) -> Option<DVec3> {
    if depth > 12 || !seen.insert(id) {
        return None;
    }
    let inst = m.x.get(id)?;
    if inst.is("CURVE_STYLE") || inst.is("POINT_STYLE") || inst.is("TEXT_STYLE") {
        return None;
    }
    if let Some(r) = inst.part("COLOUR_RGB") {
        let c: Vec<f64> = r.args.iter().skip(1).filter_map(real_of).collect();
        if c.len() == 3 && c.iter().all(|v| v.is_finite()) {
            return Some(DVec3::new(c[0], c[1], c[2]).clamp(DVec3::ZERO, DVec3::ONE));
        }
        return None;
    }
    if let Some(r) = inst.part("DRAUGHTING_PRE_DEFINED_COLOUR") {
        let name = match r.args.first() {
            Some(Value::Str(s)) => s.to_ascii_lowercase(),
            _ => String::new(),
        };
        return PREDEFINED.iter().find(|(n, _)| *n == name).map(|(_, c)| DVec3::from_array(*c));
    }
    fn refs(v: &Value, out: &mut Vec<u64>) {
        match v {
            Value::Ref(r) => out.push(*r),
            Value::List(l) | Value::Typed(_, l) => l.iter().for_each(|x| refs(x, out)),
            _ => {}
        }
    }
    let mut next = Vec::new();
    for r in &inst.records {
        r.args.iter().for_each(|a| refs(a, &mut next));
    }
    next.into_iter().find_map(|n| style_colour(m, n, depth + 1, seen))
}

/// Item (face, shell, solid) to colour, from every STYLED_ITEM (overriding ones last).
fn colours(m: &Model) -> HashMap<u64, DVec3> {
    let mut out = HashMap::new();
    let mut styled: Vec<&part21::Instance> = m.x.instances.iter().filter(|i| i.is("STYLED_ITEM")).collect();
    styled.sort_by_key(|i| i.is("OVER_RIDING_STYLED_ITEM"));
    for inst in styled {
        let Some(rec) = inst.part("STYLED_ITEM") else { continue };
        let (Some(Value::List(styles)), Some(Value::Ref(item))) = (rec.args.get(1), rec.args.get(2)) else { continue };
        let mut seen = HashSet::new();
        let c = styles
            .iter()
            .filter_map(|s| if let Value::Ref(r) = s { Some(*r) } else { None })
            .find_map(|s| style_colour(m, s, 0, &mut seen));
        if let Some(c) = c {
            out.insert(*item, c);
        }
    }
    out
}

/// [`parse_step`], saying what it does in `progress`.
pub fn parse_step_with(
    bytes: &[u8],
    path: &Path,
    opts: &Options,
    progress: &crate::progress::Progress,
) -> Result<StepImport, ImportError> {
    let start = Instant::now();
    let mut unpacked = Vec::new();
    let bytes = if bytes.starts_with(&[0x1f, 0x8b]) {
        progress.stage("decompressing", 0);
        unpacked = gunzip(bytes).map_err(|e| ImportError::in_file(path, e))?;
        &unpacked[..]
    } else {
        bytes
    };
    progress.stage("parsing STEP", 0);
    let x = part21::parse(bytes).map_err(|e| ImportError::at(path, e.line, e.message))?;
    // The instances hold what is needed: the decompressed text goes.
    drop(unpacked);
    let (unit, angle) = units(&x);
    let m = Model { x: &x, angle };
    let mut warnings: Vec<String> = Vec::new();
    let mut warn = |line: usize, msg: &str| warnings.push(warning(path, Some(line), msg));
    let schema = x.schemas().join(", ");
    let mut report = Report {
        format: "STEP".into(),
        schema: schema.clone(),
        entities: x.instances.len(),
        units: unit,
        ..Report::default()
    };
    let mut notes = Vec::new();
    let mut placed = placements(&m, &mut |line, msg| notes.push((line, msg)));
    if placed.is_empty() {
        // No representation holds the shapes: every solid and surface model on its own.
        for inst in &x.instances {
            if inst.is("MANIFOLD_SOLID_BREP") || inst.is("BREP_WITH_VOIDS") || inst.is("SHELL_BASED_SURFACE_MODEL") {
                placed.push(Placed { items: vec![inst.id], xf: DAffine3::IDENTITY, name: String::new() });
            }
        }
    }
    for (line, msg) in notes {
        warn(line, &msg);
    }
    // Geometry of types not read: one counted warning per type.
    for (ty, u) in known::unread(&x) {
        warn(u.line, &format!("{} x {ty} unsupported (first #{}, line {}); left out", u.count, u.first, u.line));
        report.unsupported.insert(ty, u.count);
    }
    let colour_of = colours(&m);
    // Faces per placed instance, converted (surface and trims) in the shape's own space.
    let stem = path.file_stem().map_or_else(|| "model".to_string(), |s| s.to_string_lossy().into_owned());
    let mut faces: Vec<(usize, topology::Face, Option<DVec3>, bool)> = Vec::new();
    let mut skipped: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    let total: usize = placed.len();
    progress.stage("reading faces", total);
    for (k, p) in placed.iter().enumerate() {
        progress.step(k);
        let mut list = Vec::new();
        for &item in &p.items {
            if let Err(err) = faces_of(&m, item, 0, &mut Vec::new(), &mut list) {
                report.failed += 1;
                warn(err.line, &format!("{}; its faces are left out", err.text()));
            }
        }
        if faces.len() + list.len() > MAX_PLACEMENTS * 10 {
            warn(1, &format!("more than {} placed faces; the rest are left out", MAX_PLACEMENTS * 10));
            break;
        }
        for (f, within) in list {
            match m.face(f, 1, opts.tolerance) {
                Ok(face) => {
                    let colour = std::iter::once(&f).chain(within.iter().rev()).find_map(|i| colour_of.get(i)).copied();
                    let advanced = x.get(f).is_some_and(|i| i.is("ADVANCED_FACE"));
                    faces.push((k, face, colour, advanced));
                }
                Err(err) => {
                    report.failed += 1;
                    // Unsupported types are counted once per type; other failures each warned.
                    if err.message.contains("does not read yet") {
                        let ty =
                            err.message.split('(').nth(1).and_then(|s| s.split(')').next()).unwrap_or("?").to_string();
                        skipped.entry(ty).or_insert((0, err.line)).0 += 1;
                    } else {
                        warn(err.line, &format!("#{f} face skipped: {}", err.text()));
                    }
                }
            }
        }
    }
    for (ty, (n, line)) in &skipped {
        warn(*line, &format!("skipped {n} faces on {ty} surfaces (not supported yet); the first is here"));
    }
    report.skipped_types = skipped.iter().map(|(t, (n, _))| (t.clone(), *n)).collect();
    // The model's extent (from the trims where they bound the surface), for the tolerance.
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for (k, f, ..) in &faces {
        let xf = placed[*k].xf;
        let mut add = |q: DVec3| {
            let q = xf.transform_point3(q);
            (lo, hi) = (lo.min(q), hi.max(q));
        };
        if f.trims.domain_outer {
            f.surface.surface.hull_points().into_iter().for_each(&mut add);
        } else {
            for seg in f.trims.loops.iter().flat_map(|l| &l.segments) {
                for x in [0.0, 0.5] {
                    let q = seg.eval(x);
                    add(f.surface.surface.eval(q.x, q.y));
                }
            }
        }
    }
    report.diagonal = if faces.is_empty() { 0.0 } else { (hi - lo).length() };
    report.tolerance = opts.tolerance * report.diagonal;
    let mut scene = Scene::default();
    let mut materials: Vec<(DVec3, u32)> = Vec::new();
    let mut acc = ErrorSums::default();
    let mut part_patches: Vec<Vec<std::ops::Range<u32>>> = vec![Vec::new(); placed.len()];
    // The parsed file is not needed to convert the faces read from it: freed before the
    // patches are made, so the two never add up in the peak.
    drop(colour_of);
    drop(x);
    progress.stage("converting surfaces", faces.len());
    for (n, (k, f, colour, advanced)) in faces.into_iter().enumerate() {
        progress.step(n);
        report.faces += 1;
        *report.surface_types.entry(f.surface.kind.to_string()).or_insert(0) += 1;
        let material = colour_material(&mut scene, &mut materials, colour, "step");
        let type_name = if advanced { "ADVANCED_FACE" } else { "FACE_SURFACE" };
        let job = SurfaceJob {
            surface: &f.surface.surface,
            xf: placed[k].xf,
            material,
            label: format!("#{} {type_name}", f.id),
            line: f.line,
            within: None,
            entity: if advanced { ADVANCED_FACE } else { FACE_SURFACE },
            number: f.id as usize,
            name: f.name.clone(),
        };
        let trimmed = !(f.trims.domain_outer && matches!(f.surface.kind, "B-spline"));
        let trims = trimmed.then_some(Ok(f.trims));
        emit_surface(&mut scene, &mut report, &mut acc, &mut warn, &job, trims, opts.conversion, path);
        if let Some(o) = scene.origins.last() {
            part_patches[k].push(o.patches.clone());
        }
    }
    let many = placed.len() > 1;
    let mut parts = Vec::new();
    for (k, (p, patches)) in placed.iter().zip(part_patches).enumerate() {
        if patches.is_empty() {
            continue;
        }
        let name = if !p.name.trim().is_empty() {
            p.name.clone()
        } else if many {
            format!("{stem} {}", k + 1)
        } else {
            stem.clone()
        };
        parts.push(Part { name, patches, ..Part::default() });
    }
    report.parts = parts.len();
    report.colours = materials.len();
    scene.geometry_mut().parts = parts;
    report.patches = scene.patches.len();
    report.rms_error = acc.rms();
    report.seconds = start.elapsed().as_secs_f64();
    Ok(StepImport { scene, warnings, report })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn splinecage() -> Vec<u8> {
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/step/splinecage.stp"))
            .expect("splinecage.stp")
    }

    fn load(text: &[u8]) -> Result<StepImport, ImportError> {
        parse_step(text, Path::new("t.stp"), &Options::default())
    }

    #[test]
    fn splinecage_loads_with_its_faces_and_colour() {
        let r = load(&splinecage()).expect("loads");
        assert_eq!((r.report.faces, r.report.parts, r.report.colours), (4, 1, 1), "{}", r.report);
        assert_eq!(r.report.trimmed_surfaces, 4);
        assert_eq!(r.report.units, "mm");
        assert!(r.report.max_error < 1e-12 * r.report.diagonal, "{}", r.report);
        assert!(r.scene.origins.iter().all(|o| o.entity == ADVANCED_FACE && o.de_line > 0));
    }

    #[test]
    fn bad_references_and_arguments_are_named() {
        let text = String::from_utf8(splinecage()).expect("text");
        // A dangling reference: the face that needs it is left out with a warning naming it.
        let line = text.lines().position(|l| l.starts_with("#10=") || l.starts_with("#10 =")).map(|k| k + 1);
        let face = text.lines().find(|l| l.contains("ADVANCED_FACE")).expect("a face").to_string();
        let id: String = face.trim_start_matches('#').chars().take_while(char::is_ascii_digit).collect();
        let dangling = text.replacen(&face, &face.replacen(",#", ",#999999", 1), 1);
        let r = load(dangling.as_bytes()).expect("the rest loads");
        assert_eq!(r.report.faces, 3, "{}", r.report);
        assert!(
            r.warnings.iter().any(|w| w.contains(&format!("#{id} face skipped")) && w.contains("#999999")),
            "{:?} {line:?}",
            r.warnings
        );
        // Wrong argument count: the instance and its line are named.
        let short = text.replacen(&face, &format!("#{id}=ADVANCED_FACE('');"), 1);
        let r = load(short.as_bytes()).expect("the rest loads");
        assert!(
            r.warnings.iter().any(|w| w.contains(&format!("#{id} ADVANCED_FACE: has 1 arguments"))),
            "{:?}",
            r.warnings
        );
        // A syntax error names file and line.
        let bad = text.replacen(&face, &face.replacen('(', "((", 1), 1);
        let e = load(bad.as_bytes()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.starts_with("t.stp:"), "{e}");
    }

    #[test]
    fn cycles_and_mutations_never_panic() {
        // A trimmed curve trimming itself: a depth error, no overflow.
        let cyc =
            "ISO-10303-21;\nDATA;\n#1=TRIMMED_CURVE('',#1,(0.),(1.),.T.,.PARAMETER.);\nENDSEC;\nEND-ISO-10303-21;\n";
        let x = part21::parse(cyc.as_bytes()).expect("parses");
        let m = Model { x: &x, angle: 1.0 };
        let e = m.curve(1, 3, 0).err().map(|e| e.message).unwrap_or_default();
        assert!(e.contains("nested deeper"), "{e}");
        // Pseudo-random truncations, byte changes and line deletions of a real file.
        let base = splinecage();
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for _ in 0..300 {
            let mut b = base.clone();
            match next() % 3 {
                0 => b.truncate((next() % b.len() as u64) as usize),
                1 => {
                    for _ in 0..4 {
                        let k = (next() % b.len() as u64) as usize;
                        b[k] = b"#(),;.'$*0123456789ET-"[(next() % 22) as usize];
                    }
                }
                _ => {
                    let k = (next() % b.len() as u64) as usize;
                    let end = b[k..].iter().position(|&c| c == b'\n').map_or(b.len(), |e| k + e);
                    b.drain(k..end);
                }
            }
            let _ = load(&b);
        }
    }
    /// A square plate (one planar face, no pcurves) placed twice in an assembly, coloured red
    /// by its face, in inches with angles in degrees.
    const ASSEMBLY: &str = "ISO-10303-21;
HEADER;
FILE_SCHEMA(('AUTOMOTIVE_DESIGN'));
ENDSEC;
DATA;
#1=CARTESIAN_POINT('',(0.,0.,0.));
#2=DIRECTION('',(0.,0.,1.));
#3=DIRECTION('',(1.,0.,0.));
#4=AXIS2_PLACEMENT_3D('',#1,#2,#3);
#5=PLANE('',#4);
#10=CARTESIAN_POINT('',(0.,0.,0.));
#11=CARTESIAN_POINT('',(2.,0.,0.));
#12=CARTESIAN_POINT('',(2.,1.,0.));
#13=CARTESIAN_POINT('',(0.,1.,0.));
#14=VERTEX_POINT('',#10);
#15=VERTEX_POINT('',#11);
#16=VERTEX_POINT('',#12);
#17=VERTEX_POINT('',#13);
#20=DIRECTION('',(1.,0.,0.));
#21=DIRECTION('',(0.,1.,0.));
#22=VECTOR('',#20,1.);
#23=VECTOR('',#21,1.);
#24=LINE('',#10,#22);
#25=LINE('',#11,#23);
#26=LINE('',#13,#22);
#27=LINE('',#10,#23);
#30=EDGE_CURVE('',#14,#15,#24,.T.);
#31=EDGE_CURVE('',#15,#16,#25,.T.);
#32=EDGE_CURVE('',#17,#16,#26,.T.);
#33=EDGE_CURVE('',#14,#17,#27,.T.);
#34=ORIENTED_EDGE('',*,*,#30,.T.);
#35=ORIENTED_EDGE('',*,*,#31,.T.);
#36=ORIENTED_EDGE('',*,*,#32,.F.);
#37=ORIENTED_EDGE('',*,*,#33,.F.);
#38=EDGE_LOOP('',(#34,#35,#36,#37));
#39=FACE_OUTER_BOUND('',#38,.T.);
#40=ADVANCED_FACE('plate face',(#39),#5,.T.);
#41=OPEN_SHELL('',(#40));
#42=SHELL_BASED_SURFACE_MODEL('',(#41));
#50=( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );
#51=LENGTH_MEASURE_WITH_UNIT(LENGTH_MEASURE(25.4),#50);
#52=DIMENSIONAL_EXPONENTS(1.,0.,0.,0.,0.,0.,0.);
#53=( CONVERSION_BASED_UNIT('INCH',#51) LENGTH_UNIT() NAMED_UNIT(#52) );
#54=( NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.) );
#55=PLANE_ANGLE_MEASURE_WITH_UNIT(PLANE_ANGLE_MEASURE(0.0174532925199433),#54);
#56=( CONVERSION_BASED_UNIT('DEGREE',#55) NAMED_UNIT(#52) PLANE_ANGLE_UNIT() );
#57=( GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#53,#56)) REPRESENTATION_CONTEXT('','') );
#60=MANIFOLD_SURFACE_SHAPE_REPRESENTATION('plate',(#42,#4),#57);
#61=SHAPE_REPRESENTATION('assembly',(#4),#57);
#70=CARTESIAN_POINT('',(10.,0.,0.));
#71=AXIS2_PLACEMENT_3D('',#70,#2,#21);
#72=ITEM_DEFINED_TRANSFORMATION('','',#4,#71);
#73=( REPRESENTATION_RELATIONSHIP('','',#60,#61) REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION(#72) SHAPE_REPRESENTATION_RELATIONSHIP() );
#74=ITEM_DEFINED_TRANSFORMATION('','',#4,#4);
#75=( REPRESENTATION_RELATIONSHIP('','',#60,#61) REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION(#74) SHAPE_REPRESENTATION_RELATIONSHIP() );
#80=PRODUCT('plate','Plate','',(#81));
#81=PRODUCT_CONTEXT('',#82,'mechanical');
#82=APPLICATION_CONTEXT('');
#83=PRODUCT_DEFINITION_FORMATION('','',#80);
#84=PRODUCT_DEFINITION('design','',#83,#85);
#85=PRODUCT_DEFINITION_CONTEXT('part definition',#82,'design');
#86=PRODUCT_DEFINITION_SHAPE('','',#84);
#87=SHAPE_DEFINITION_REPRESENTATION(#86,#60);
#90=COLOUR_RGB('',1.,0.,0.);
#91=FILL_AREA_STYLE_COLOUR('',#90);
#92=FILL_AREA_STYLE('',(#91));
#93=SURFACE_STYLE_FILL_AREA(#92);
#94=SURFACE_SIDE_STYLE('',(#93));
#95=SURFACE_STYLE_USAGE(.BOTH.,#94);
#96=PRESENTATION_STYLE_ASSIGNMENT((#95));
#97=STYLED_ITEM('color',(#96),#40);
ENDSEC;
END-ISO-10303-21;
";

    #[test]
    fn unread_geometry_is_counted_once_per_type_and_the_rest_stays_quiet() {
        // The assembly's products, contexts, units and styles: no warning at all.
        let r = load(ASSEMBLY.as_bytes()).expect("loads");
        let unsupported = |r: &StepImport| r.warnings.iter().filter(|w| w.contains("unsupported")).count();
        assert!(unsupported(&r) == 0 && r.report.unsupported.is_empty(), "{:?}", r.warnings);
        // Two polylines and a curve-bounded surface: one counted warning per type, naming the
        // first instance and its line.
        let text = ASSEMBLY.replace(
            "ENDSEC;\nEND",
            "#98=POLYLINE('',(#10,#11));\n#99=POLYLINE('',(#11,#12));\n\
             #100=(BOUNDED_SURFACE() CURVE_BOUNDED_SURFACE('',#5,(),.F.) GEOMETRIC_REPRESENTATION_ITEM() \
             REPRESENTATION_ITEM('') SURFACE());\nENDSEC;\nEND",
        );
        let line = text.lines().position(|l| l.starts_with("#98=")).expect("#98") + 1;
        let r = load(text.as_bytes()).expect("loads");
        let want = format!("2 x POLYLINE unsupported (first #98, line {line})");
        assert!(
            r.warnings.iter().any(|w| w.contains(&want) && w.starts_with(&format!("t.stp:{line}"))),
            "{:?}",
            r.warnings
        );
        assert!(r.warnings.iter().any(|w| w.contains("1 x CURVE_BOUNDED_SURFACE unsupported (first #100")));
        assert_eq!(unsupported(&r), 2, "{:?}", r.warnings);
        assert_eq!(r.report.unsupported.get("POLYLINE"), Some(&2));
        assert!(r.report.skipped_summary().contains("2 x POLYLINE"), "{}", r.report.skipped_summary());
        assert_eq!(r.report.faces, 2);
    }

    #[test]
    fn mapped_items_place_their_representation() {
        // The plate placed by two MAPPED_ITEMs of one REPRESENTATION_MAP (ISO 10303-43)
        // instead of two relationships: at its origin and moved by 10 along x.
        let mut text = ASSEMBLY.to_string();
        for k in ["#73=", "#75="] {
            let a = text.find(k).expect("relationship");
            let b = a + text[a..].find('\n').expect("line end") + 1;
            text.replace_range(a..b, "");
        }
        let text = text.replace(
            "#61=SHAPE_REPRESENTATION('assembly',(#4),#57);",
            "#61=SHAPE_REPRESENTATION('assembly',(#4,#77,#78),#57);\n\
             #76=REPRESENTATION_MAP(#4,#60);\n#77=MAPPED_ITEM('',#76,#71);\n#78=MAPPED_ITEM('',#76,#4);",
        );
        let r = load(text.as_bytes()).expect("loads");
        assert_eq!((r.report.faces, r.report.parts), (2, 2), "{}\n{:?}", r.report, r.warnings);
        assert!(r.report.unsupported.is_empty(), "{:?}", r.report.unsupported);
        let centres: Vec<DVec3> =
            r.scene.parts.iter().map(|p| r.scene.patches[p.patches[0].start as usize].patch.eval(0.5, 0.5)).collect();
        assert!(centres.iter().any(|c| c.x > 5.0) && centres.iter().any(|c| c.x < 5.0), "{centres:?}");
    }

    #[test]
    fn an_assembly_places_each_instance_with_its_name_colour_and_unit() {
        let r = load(ASSEMBLY.as_bytes()).expect("loads");
        assert_eq!((r.report.faces, r.report.parts, r.report.colours), (2, 2, 1), "{}", r.report);
        assert_eq!(r.report.units, "inch");
        assert_eq!(r.scene.parts.iter().map(|p| p.name.as_str()).collect::<Vec<_>>(), ["Plate", "Plate"]);
        // The second placement: moved by 10 along x and turned 90 degrees about z.
        let b = |k: usize| {
            let range = r.scene.parts[k].patches[0].clone();
            let p = &r.scene.patches[range.start as usize].patch;
            (p.eval(0.5, 0.5), r.scene.patches[range.start as usize].material)
        };
        let (mut centres, mut mats) = (Vec::new(), Vec::new());
        for k in 0..2 {
            let (c, m) = b(k);
            centres.push(c);
            mats.push(m);
        }
        assert!(mats.iter().all(|&m| m == 1), "{mats:?}");
        assert!(r.scene.shading.materials[1].name.contains("1.00 0.00 0.00"));
        // Each plate's trims bound it exactly: the loop is the plate's outline in (u, v).
        let t = &r.scene.trim_surfaces[0];
        assert_eq!(t.loops.len(), 1);
        let corners: Vec<glam::DVec2> = t.loops[0].segments.iter().map(|s| s.start()).collect();
        assert_eq!(
            corners,
            [glam::DVec2::ZERO, glam::DVec2::new(2.0, 0.0), glam::DVec2::new(2.0, 1.0), glam::DVec2::new(0.0, 1.0)]
        );
        let moved = centres.iter().any(|c| c.x > 5.0);
        assert!(moved && centres.iter().any(|c| c.x < 5.0), "{centres:?}");
    }
}
