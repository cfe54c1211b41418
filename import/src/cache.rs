//! The converted-model cache: an IGES file's conversion (patches, trims, materials, parts,
//! patch origins, report, warnings) in a versioned binary file, keyed by the source's content
//! hash and the tolerance, so a large model opens without converting it again.
//!
//! Layout (little endian, the worker protocol's [`WireWriter`] encoding): magic `FFMODEL\0`,
//! format version, key (source hash, source length, tolerance bits, conversion), payload length, payload,
//! then a hash of the payload. A file with another magic, version or key is stale and rebuilt;
//! one whose payload hash or decoding fails is corrupt and rebuilt, with a warning: a cache is
//! never trusted blindly.
//!
//! Beside the models, the builds of big scenes ([`trace_scene`]): their split and BVH, keyed
//! by a hash of the scene's geometry, so a scene opened again traces at once.

use std::path::{Path, PathBuf};

use renderer::material::btf;
use renderer::memory::MemoryError;
use renderer::scene::{Part, PatchOrigin, Scene};
use renderer::session::scene_wire::{decode_scene, encode_scene};
use renderer::session::wire::{WireError, WireReader, WireWriter, content_hash};
use renderer::trace_scene::cache as build_cache;
use renderer::trace_scene::{GeometrySettings, TraceScene};
use renderer::trim::prepared::TrimBuildSettings;

use crate::iges::{Conversion, Report};

const MAGIC: &[u8; 8] = b"FFMODEL\0";
/// Bump on any change to the payload or to the conversion itself.
pub const CACHE_VERSION: u32 = 6;

/// What identifies one conversion of one source file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CacheKey {
    pub source_hash: u64,
    pub source_len: u64,
    pub tolerance: f64,
    pub conversion: Conversion,
}

impl CacheKey {
    pub fn new(source: &[u8], tolerance: f64, conversion: Conversion) -> Self {
        Self { source_hash: content_hash(source), source_len: source.len() as u64, tolerance, conversion }
    }

    fn put(&self, w: &mut WireWriter) {
        w.u64(self.source_hash);
        w.u64(self.source_len);
        w.f64(self.tolerance);
        w.u8(self.conversion as u8);
    }
}

/// A cached conversion.
#[derive(Clone, Debug)]
pub struct Cached {
    pub scene: Scene,
    pub report: Report,
    pub warnings: Vec<String>,
}

/// Why a cache file was not used.
#[derive(Debug, thiserror::Error)]
pub enum CacheMiss {
    #[error("no cache file")]
    Absent,
    #[error("written by cache format {0}, this program reads {CACHE_VERSION}")]
    OldVersion(u32),
    #[error("made from another version of the source file or another tolerance")]
    OtherKey,
    #[error("corrupt: {0}")]
    Corrupt(String),
}

/// Where the cache for `source` converted at `tolerance` lives in `dir`.
pub fn cache_path(dir: &Path, source: &Path, key: &CacheKey) -> PathBuf {
    let stem = source.file_stem().map_or_else(|| "model".into(), |s| s.to_string_lossy().into_owned());
    let kind = match key.conversion {
        Conversion::Exact => "exact",
        Conversion::Bicubic => "bicubic",
    };
    dir.join(format!("{stem}-{:016x}-{:016x}-{kind}.ffmodel", key.source_hash, key.tolerance.to_bits()))
}

/// The default cache folder: `$FREEFORM_CACHE_DIR`, else `$XDG_CACHE_HOME/freeform`, else
/// `~/.cache/freeform`.
pub fn default_dir() -> Option<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    var("FREEFORM_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("freeform")))
        .or_else(|| var("HOME").map(|d| d.join(".cache/freeform")))
}

fn put_report(w: &mut WireWriter, r: &Report) {
    for v in [
        r.entities,
        r.nurbs_surfaces,
        r.trimmed_surfaces,
        r.trim_curves,
        r.loops,
        r.bezier_pieces,
        r.exact_pieces,
        r.approximated_pieces,
        r.reduced_pieces,
        r.patches,
        r.trim_segments,
        r.blanked,
        r.failed,
    ] {
        w.u64(v as u64);
    }
    w.u64(r.skipped.len() as u64);
    for (t, (n, line)) in &r.skipped {
        w.u64(*t as i64 as u64);
        w.u64(*n as u64);
        w.u64(*line as u64);
    }
    for v in [r.tolerance, r.diagonal, r.max_error, r.rms_error, r.max_trim_error, r.max_reduction_bound, r.seconds] {
        w.f64(v);
    }
    w.str(&r.units);
    w.u64(r.patch_kinds.len() as u64);
    for (&(m, n, rational), &k) in &r.patch_kinds {
        w.u8(m as u8);
        w.u8(n as u8);
        w.u8(rational as u8);
        w.u64(k as u64);
    }
}

fn get_report(rd: &mut WireReader) -> Result<Report, WireError> {
    let mut n = [0usize; 13];
    for x in &mut n {
        *x = rd.u64("report count")? as usize;
    }
    let mut r = Report {
        entities: n[0],
        nurbs_surfaces: n[1],
        trimmed_surfaces: n[2],
        trim_curves: n[3],
        loops: n[4],
        bezier_pieces: n[5],
        exact_pieces: n[6],
        approximated_pieces: n[7],
        reduced_pieces: n[8],
        patches: n[9],
        trim_segments: n[10],
        blanked: n[11],
        failed: n[12],
        ..Report::default()
    };
    for _ in 0..rd.count(24, "skipped types")? {
        let t = rd.u64("skipped type")? as i64 as i32;
        let count = rd.u64("skipped count")? as usize;
        r.skipped.insert(t, (count, rd.u64("skipped line")? as usize));
    }
    let mut f = [0.0; 7];
    for x in &mut f {
        *x = rd.f64("report value")?;
    }
    [r.tolerance, r.diagonal, r.max_error, r.rms_error, r.max_trim_error, r.max_reduction_bound, r.seconds] = f;
    r.units = rd.str("units")?;
    for _ in 0..rd.count(11, "patch kinds")? {
        let (m, n, rational) = (rd.u8("patch kind")?, rd.u8("patch kind")?, rd.u8("patch kind")? != 0);
        r.patch_kinds.insert((m as usize, n as usize, rational), rd.u64("patch kind count")? as usize);
    }
    Ok(r)
}

fn put_range(w: &mut WireWriter, r: &std::ops::Range<u32>) {
    w.u32(r.start);
    w.u32(r.end);
}

fn get_range(rd: &mut WireReader, what: &'static str) -> Result<std::ops::Range<u32>, WireError> {
    let (a, b) = (rd.u32(what)?, rd.u32(what)?);
    if a > b {
        return Err(WireError::Invalid { what, value: a as u64 });
    }
    Ok(a..b)
}

fn encode_payload(scene: &Scene, report: &Report, warnings: &[String]) -> Vec<u8> {
    let mut w = WireWriter::default();
    w.bytes(&encode_scene(scene));
    w.u64(scene.origins.len() as u64);
    for o in &scene.origins {
        put_range(&mut w, &o.patches);
        w.str(&o.file);
        w.u64(o.entity as i64 as u64);
        w.u64(o.de_line as u64);
        w.str(&o.name);
        w.u32(o.degree.0);
        w.u32(o.degree.1);
        w.u8(o.rational as u8);
        w.u32(o.pieces);
        w.u8(o.approximated as u8);
        w.f64(o.max_error);
    }
    w.u64(scene.parts.len() as u64);
    for p in &scene.parts {
        w.str(&p.name);
        for ranges in [&p.patches, &p.triangles] {
            w.u64(ranges.len() as u64);
            ranges.iter().for_each(|r| put_range(&mut w, r));
        }
    }
    put_report(&mut w, report);
    w.u64(warnings.len() as u64);
    warnings.iter().for_each(|s| w.str(s));
    w.buf
}

fn decode_payload(bytes: &[u8]) -> Result<Cached, WireError> {
    let mut rd = WireReader::new(bytes);
    let mut scene = decode_scene(rd.bytes("scene")?)?;
    for _ in 0..rd.count(40, "origins")? {
        scene.geometry_mut().origins.push(PatchOrigin {
            patches: get_range(&mut rd, "origin patches")?,
            file: rd.str("origin file")?,
            entity: rd.u64("origin entity")? as i64 as i32,
            de_line: rd.u64("origin DE")? as usize,
            name: rd.str("origin name")?,
            degree: (rd.u32("degree")?, rd.u32("degree")?),
            rational: rd.bool("rational")?,
            pieces: rd.u32("pieces")?,
            approximated: rd.bool("approximated")?,
            max_error: rd.f64("origin error")?,
        });
    }
    for _ in 0..rd.count(24, "parts")? {
        let name = rd.str("part name")?;
        let mut ranges = [Vec::new(), Vec::new()];
        for r in &mut ranges {
            for _ in 0..rd.count(8, "part ranges")? {
                r.push(get_range(&mut rd, "part range")?);
            }
        }
        let [patches, triangles] = ranges;
        scene.geometry_mut().parts.push(Part { name, patches, triangles });
    }
    let report = get_report(&mut rd)?;
    let mut warnings = Vec::new();
    for _ in 0..rd.count(8, "warnings")? {
        warnings.push(rd.str("warning")?);
    }
    rd.finish()?;
    let n = scene.patches.len() as u32;
    if scene.origins.iter().any(|o| o.patches.end > n) || scene.parts.iter().flat_map(|p| &p.patches).any(|r| r.end > n)
    {
        return Err(WireError::Invalid { what: "patch range", value: n as u64 });
    }
    Ok(Cached { scene, report, warnings })
}

/// The cache file's bytes.
pub fn encode(key: &CacheKey, scene: &Scene, report: &Report, warnings: &[String]) -> Vec<u8> {
    let payload = encode_payload(scene, report, warnings);
    let mut w = WireWriter::default();
    w.buf.extend_from_slice(MAGIC);
    w.u32(CACHE_VERSION);
    key.put(&mut w);
    w.bytes(&payload);
    w.u64(content_hash(&payload));
    w.buf
}

/// Reads a cache file's bytes made for `key` (`None`: any source, as for a model file
/// written by `freeform import --out`).
pub fn decode(bytes: &[u8], key: Option<&CacheKey>) -> Result<Cached, CacheMiss> {
    let corrupt = |e: WireError| CacheMiss::Corrupt(e.to_string());
    if bytes.len() < 12 || &bytes[..8] != MAGIC {
        return Err(CacheMiss::Corrupt("not a Freeform model cache (bad magic)".into()));
    }
    let mut rd = WireReader::new(&bytes[8..]);
    let version = rd.u32("version").map_err(corrupt)?;
    if version != CACHE_VERSION {
        return Err(CacheMiss::OldVersion(version));
    }
    let mut stored = WireWriter::default();
    for _ in 0..2 {
        stored.u64(rd.u64("key").map_err(corrupt)?);
    }
    stored.f64(rd.f64("key").map_err(corrupt)?);
    stored.u8(rd.u8("key").map_err(corrupt)?);
    if let Some(key) = key {
        let mut k = WireWriter::default();
        key.put(&mut k);
        if stored.buf != k.buf {
            return Err(CacheMiss::OtherKey);
        }
    }
    let payload = rd.bytes("payload").map_err(corrupt)?;
    let hash = rd.u64("payload hash").map_err(corrupt)?;
    rd.finish().map_err(corrupt)?;
    if hash != content_hash(payload) {
        return Err(CacheMiss::Corrupt("the payload hash does not match".into()));
    }
    decode_payload(payload).map_err(corrupt)
}

/// Reads the cache at `path` (for `key`, if given).
pub fn read(path: &Path, key: Option<&CacheKey>) -> Result<Cached, CacheMiss> {
    match std::fs::read(path) {
        Ok(bytes) => decode(&bytes, key),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(CacheMiss::Absent),
        Err(e) => Err(CacheMiss::Corrupt(format!("cannot read: {e}"))),
    }
}

/// Writes the cache atomically (a temporary file renamed into place).
pub fn write(path: &Path, key: &CacheKey, scene: &Scene, report: &Report, warnings: &[String]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, encode(key, scene, report, warnings))?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// A generated BTF (`btf::generate`: minutes of measuring and compressing at larger sizes),
/// read from `dir` when made there before with the same material, size, settings and
/// generator, else generated and stored there. A damaged cache file is made again with a
/// note; a cache that cannot be written is noted and the BTF still returned.
pub fn generated_btf(
    dir: Option<&Path>,
    kind: btf::MaterialKind,
    size: usize,
    settings: &btf::CompressSettings,
    notes: &mut Vec<String>,
) -> btf::Btf {
    let Some(dir) = dir else { return btf::generate(kind, size, settings) };
    let (c, k, it, re) = (settings.clusters, settings.components, settings.iterations, settings.reassign);
    let (g, v) = (btf::GENERATOR_VERSION, btf::file::VERSION);
    let name = format!("btf-{}-{size}-{c}x{k}-{it}-{re}-g{g}-v{v}.btf", kind.name());
    let path = dir.join(name);
    match btf::file::read(&path) {
        Ok(b) if b.source == Some(kind) && (b.width, b.height) == (size, size) => return b,
        Ok(_) => notes.push(format!("{}: not the BTF its name says; generated again", path.display())),
        Err(e) if matches!(&e.kind, btf::file::FileErrorKind::Io(io) if io.kind() == std::io::ErrorKind::NotFound) => {}
        Err(e) => notes.push(format!("{e}; generated again")),
    }
    let b = btf::generate(kind, size, settings);
    if let Err(e) = std::fs::create_dir_all(dir)
        .map_err(|e| e.to_string())
        .and_then(|_| btf::file::write(&path, &b).map_err(|e| e.to_string()))
    {
        notes.push(format!("the generated BTF is not cached: {e}"));
    }
    b
}

/// Builds that take less than this are not worth a cache file.
const BUILD_WORTH_CACHING_SECONDS: f64 = 1.0;
/// Build files a cache folder keeps; the least recently used beyond these are removed.
const BUILD_FILES_KEPT: usize = 8;

/// `scene`'s traceable form with the default settings: read back from `dir` when this scene
/// was built before (`renderer::trace_scene::cache`), else built (checked against the memory
/// limit first) and, when that took a second or more, saved there. `notes` say where it came
/// from, and why a file was not used or not written; neither stops the build.
pub fn trace_scene(scene: &Scene, dir: Option<&Path>, notes: &mut Vec<String>) -> Result<TraceScene, MemoryError> {
    trace_scene_kept_after(scene, dir, BUILD_WORTH_CACHING_SECONDS, notes)
}

/// [`trace_scene`], saving builds that take `min_seconds` or more.
pub fn trace_scene_kept_after(
    scene: &Scene,
    dir: Option<&Path>,
    min_seconds: f64,
    notes: &mut Vec<String>,
) -> Result<TraceScene, MemoryError> {
    let (g, t) = (GeometrySettings::default(), TrimBuildSettings::default());
    let Some(dir) = dir else { return TraceScene::try_build(scene, &g) };
    let key = build_cache::key(scene, &g, &t);
    let path = dir.join(format!("build-{key:016x}.ffbuild"));
    if let Ok(meta) = std::fs::metadata(&path) {
        // The file and the tree read from it.
        renderer::memory::check(2 * meta.len(), || format!("reading the build {}", path.display()))?;
        let read = std::fs::read(&path)
            .map_err(|e| e.to_string())
            .and_then(|b| build_cache::decode(&b, key, scene, &g, &t).map_err(|e| e.to_string()));
        match read {
            Ok(ts) => {
                // Recently used: the last to be removed.
                let _ = std::fs::File::options()
                    .write(true)
                    .open(&path)
                    .and_then(|f| f.set_modified(std::time::SystemTime::now()));
                notes.push(format!("the scene's split and BVH read from the cache {}", path.display()));
                return Ok(ts);
            }
            Err(e) => notes.push(format!("{}: {e}; built again", path.display())),
        }
    }
    let ts = TraceScene::try_build(scene, &g)?;
    if ts.stats.split_seconds + ts.stats.bvh_seconds >= min_seconds {
        let written = std::fs::create_dir_all(dir).and_then(|_| {
            let tmp = path.with_extension(format!("tmp{}", std::process::id()));
            std::fs::write(&tmp, build_cache::encode(&ts, key))?;
            std::fs::rename(&tmp, &path).inspect_err(|_| {
                let _ = std::fs::remove_file(&tmp);
            })
        });
        match written {
            Ok(()) => prune_builds(dir),
            Err(e) => notes.push(format!("the scene's build is not cached in {}: {e}", dir.display())),
        }
    }
    Ok(ts)
}

/// Removes the least recently used build files of `dir` beyond [`BUILD_FILES_KEPT`].
fn prune_builds(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut builds: Vec<(std::time::SystemTime, PathBuf)> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".ffbuild"))
        .filter_map(|e| Some((e.metadata().ok()?.modified().ok()?, e.path())))
        .collect();
    builds.sort_by_key(|b| std::cmp::Reverse(b.0));
    for (_, p) in builds.iter().skip(BUILD_FILES_KEPT) {
        let _ = std::fs::remove_file(p);
    }
}
