//! The converted-model cache: an IGES file's conversion (patches, trims, materials, parts,
//! patch origins, report, warnings) in a versioned binary file, keyed by the source's content
//! hash and the tolerance, so a large model opens without converting it again.
//!
//! Layout: magic `FFMODEL\0`, format version, key (source hash, source length, tolerance bits,
//! conversion), payload length, payload ([`codec`]: the scene, report and warnings), then a hash
//! of the payload. A file with another magic, version or key is stale and rebuilt;
//! one whose payload hash or decoding fails is corrupt and rebuilt, with a warning: a cache is
//! never trusted blindly.
//!
//! Beside the models, the builds of big scenes ([`trace_scene`]): their split and BVH, keyed
//! by a hash of the scene's geometry, so a scene opened again traces at once.

use std::path::{Path, PathBuf};

use renderer::codec;
use renderer::material::btf;
use renderer::memory::MemoryError;
use renderer::scene::Scene;
use renderer::session::wire::{WireError, WireReader, WireWriter, content_hash};
use renderer::trace_scene::cache as build_cache;
use renderer::trace_scene::{GeometrySettings, TraceScene};
use renderer::trim::prepared::TrimBuildSettings;

use crate::iges::{Conversion, Report};

const MAGIC: &[u8; 8] = b"FFMODEL\0";
/// Bump on any change to the payload or to the conversion itself.
pub const CACHE_VERSION: u32 = 13;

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

fn encode_payload(scene: &Scene, report: &Report, warnings: &[String]) -> Vec<u8> {
    codec::encode(&(scene, report, warnings))
}

fn decode_payload(bytes: &[u8]) -> Result<Cached, WireError> {
    let (scene, report, warnings): (Scene, Report, Vec<String>) = codec::decode(bytes, "cached model")?;
    let (n, nt) = (scene.patches.len() as u32, scene.triangles.len() as u32);
    let bad = |r: &std::ops::Range<u32>, n: u32| r.start > r.end || r.end > n;
    if scene.origins.iter().any(|o| bad(&o.patches, n))
        || scene.parts.iter().any(|p| p.patches.iter().any(|r| bad(r, n)) || p.triangles.iter().any(|r| bad(r, nt)))
    {
        return Err(WireError::Invalid { what: "patch range", value: n as u64 });
    }
    scene.validate().map_err(|e| WireError::Rejected { what: "cached model", reason: e.to_string() })?;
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
