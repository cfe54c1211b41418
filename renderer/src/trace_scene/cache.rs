//! A scene's build as bytes (its sub-patches after the trim preprocess, their patches' sizes
//! and the 4-wide BVH), so that a big scene opened again skips the split and the BVH build.
//! Keyed by a hash of everything the build reads (patches, triangles, trims, settings and this
//! format's version); read back with every length, hash and index checked, so a stale,
//! truncated or corrupt file is a miss, never a wrong tree or a panic.

use glam::{Vec3, Vec4};

use super::{Derived, TRIANGLE_BIT, TraceScene};
use crate::accel::wide::{Bvh4, Node4};
use crate::codec::encode as codec;
use crate::geometry::patch::Patch;
use crate::geometry::subpatch::SubPatch;
use crate::geometry::triangle::Triangle;
use crate::math::Aabb;
use crate::sampling::mix64;
use crate::scene::Geometry;
use crate::session::wire::{WireError, WireReader, WireWriter, content_hash, f32_at, u32_at};
use crate::trace_scene::{BuildStats, GeometrySettings};
use crate::trim::prepared::{PreparedTrims, TrimBuildSettings};

const MAGIC: &[u8; 8] = b"FFBUILD\0";
/// Raised whenever the build's output changes for the same input (new split rules, say).
pub const VERSION: u32 = 4;

/// Magic, version, key and payload hash.
pub const HEADER_BYTES: usize = 28;
const SUBPATCH_BYTES: usize = 88;
const NODE_BYTES: usize = 128;

/// The key of `scene`'s build under these settings: a hash of its patches, triangles and
/// trims, the settings and [`VERSION`] (materials, lights and names do not change the build).
pub fn key(scene: &Geometry, settings: &GeometrySettings, trim: &TrimBuildSettings) -> u64 {
    let mut h = content_hash(&VERSION.to_le_bytes());
    let mut w = WireWriter::default();
    let fold = |w: &mut WireWriter, h: &mut u64| {
        *h = mix64(*h ^ content_hash(&w.buf));
        w.buf.clear();
    };
    w.buf.extend(codec(settings));
    w.str(&format!("{trim:?}"));
    w.u64(scene.patches.len() as u64);
    for chunk in scene.patches.chunks(256) {
        let patches: Vec<&Patch> = chunk.iter().map(|p| &p.patch).collect();
        w.buf.extend(codec(&patches));
        fold(&mut w, &mut h);
    }
    w.u64(scene.triangles.len() as u64);
    for t in &scene.triangles {
        t.tri.v.iter().for_each(|v| w.dvec3(*v));
        if w.buf.len() > 1 << 16 {
            fold(&mut w, &mut h);
        }
    }
    w.buf.extend(codec(&(&scene.trim_surfaces, &scene.patch_trims)));
    fold(&mut w, &mut h);
    h
}

/// The build of `ts` as bytes under `key`.
pub fn encode(ts: &TraceScene, key: u64) -> Vec<u8> {
    let mut w = WireWriter {
        buf: Vec::with_capacity(
            256 + ts.patch_diag.len() * 8
                + ts.subpatches.len() * SUBPATCH_BYTES
                + ts.bvh.nodes.len() * NODE_BYTES
                + ts.bvh.refs.len() * 4,
        ),
    };
    let BuildStats { patches, subpatches, triangles, nodes, depth, split_seconds, bvh_seconds, memory_bytes } =
        ts.stats;
    for n in [patches, subpatches, triangles, nodes, depth, memory_bytes] {
        w.u64(n as u64);
    }
    w.f64(split_seconds);
    w.f64(bvh_seconds);
    w.dvec3(ts.bounds.min);
    w.dvec3(ts.bounds.max);
    ts.patch_diag.iter().for_each(|d| w.f64(*d));
    w.u64(ts.subpatches.len() as u64);
    for s in &ts.subpatches {
        let SubPatch { patch, u0, u1, v0, v1, cone_axis, cone_sin, corners, slack } = *s;
        w.u32(patch);
        [u0, u1, v0, v1].into_iter().for_each(|x| w.f32(x));
        w.vec3(cone_axis);
        w.f32(cone_sin);
        corners.iter().for_each(|c| w.vec3(*c));
        w.f32(slack);
    }
    w.u32(ts.bvh.root_leaf());
    w.u64(ts.bvh.refs.len() as u64);
    ts.bvh.refs.iter().for_each(|r| w.u32(*r));
    w.u64(ts.bvh.nodes.len() as u64);
    for n in &ts.bvh.nodes {
        let Node4 { planes, index, count } = *n;
        for v in planes {
            v.to_array().into_iter().for_each(|x| w.f32(x));
        }
        index.iter().chain(&count).for_each(|x| w.u32(*x));
    }
    let t = &ts.trims.stats;
    for n in [t.trimmed_subpatches, t.culled_subpatches, t.shrunk_subpatches, t.culled_patches] {
        w.u64(n as u64);
    }
    w.f64(t.box_area_before);
    w.f64(t.box_area_after);
    seal(&w.buf, key)
}

/// The bytes of a build file whose payload is `payload`: magic, [`VERSION`], `key` and the
/// payload's hash, then the payload ([`HEADER_BYTES`] before it).
pub fn seal(payload: &[u8], key: u64) -> Vec<u8> {
    let mut out = Vec::with_capacity(payload.len() + HEADER_BYTES);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&key.to_le_bytes());
    out.extend_from_slice(&content_hash(payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// Why bytes are not the build wanted.
#[derive(Debug, thiserror::Error)]
pub enum CacheMiss {
    #[error("not a build file")]
    Magic,
    #[error("format version {0}, this build reads {VERSION}")]
    Version(u32),
    #[error("built from another scene or settings")]
    Key,
    #[error("its contents do not match their hash (damaged)")]
    Hash,
    #[error("{0}")]
    Wire(#[from] WireError),
    #[error("{0}")]
    Invalid(String),
}

/// `scene`'s traceable form from `bytes` as [`encode`] wrote them under `key` (the key of
/// `scene` and these settings): the trims' grids are rebuilt (they are cheap), the rest read.
pub fn decode(
    bytes: &[u8],
    key: u64,
    scene: &Geometry,
    settings: &GeometrySettings,
    trim: &TrimBuildSettings,
) -> Result<TraceScene, CacheMiss> {
    let mut r = WireReader::new(bytes);
    let magic = r.u64("magic").map_err(|_| CacheMiss::Magic)?;
    if magic.to_le_bytes() != *MAGIC {
        return Err(CacheMiss::Magic);
    }
    let version = r.u32("version")?;
    if version != VERSION {
        return Err(CacheMiss::Version(version));
    }
    if r.u64("key")? != key {
        return Err(CacheMiss::Key);
    }
    let hash = r.u64("hash")?;
    let payload = r.rest();
    if content_hash(payload) != hash {
        return Err(CacheMiss::Hash);
    }
    let mut r = WireReader::new(payload);
    let mut counts = [0usize; 6];
    for c in counts.iter_mut() {
        *c = r.u64("build counts")? as usize;
    }
    let [patches, n_sub, triangles, nodes, depth, memory_bytes] = counts;
    if patches != scene.patches.len() || triangles != scene.triangles.len() {
        return Err(CacheMiss::Key);
    }
    let (split_seconds, bvh_seconds) = (r.f64("split seconds")?, r.f64("BVH seconds")?);
    let bounds = Aabb { min: r.dvec3("bounds")?, max: r.dvec3("bounds")? };
    let patch_diag: Vec<f64> = r.records(patches, 8, "patch sizes")?.map(|b| f64_at(b, 0)).collect();
    let n = r.count(SUBPATCH_BYTES, "sub-patches")?;
    if n != n_sub {
        return Err(CacheMiss::Invalid(format!("{n} sub-patches, {n_sub} counted")));
    }
    let vec3 = |b: &[u8], k: usize| Vec3::new(f32_at(b, k), f32_at(b, k + 4), f32_at(b, k + 8));
    let subpatches: Vec<SubPatch> = r
        .records(n, SUBPATCH_BYTES, "sub-patches")?
        .map(|b| SubPatch {
            patch: u32_at(b, 0),
            u0: f32_at(b, 4),
            u1: f32_at(b, 8),
            v0: f32_at(b, 12),
            v1: f32_at(b, 16),
            cone_axis: vec3(b, 20),
            cone_sin: f32_at(b, 32),
            corners: [vec3(b, 36), vec3(b, 48), vec3(b, 60), vec3(b, 72)],
            slack: f32_at(b, 84),
        })
        .collect();
    if let Some(s) = subpatches.iter().find(|s| s.patch as usize >= patches) {
        return Err(CacheMiss::Invalid(format!("a sub-patch of patch {} of {patches}", s.patch)));
    }
    // A piece's own numbers as the split makes them (a NaN range would leave nothing for the
    // subdivision fallback to cull: a search of every branch to its full depth).
    let range = |a: f32, b: f32| (0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b) && a < b;
    let sane = |s: &SubPatch| {
        range(s.u0, s.u1)
            && range(s.v0, s.v1)
            && s.cone_axis.is_finite()
            && s.cone_sin >= 0.0
            && s.cone_sin.is_finite()
            && s.corners.iter().all(|c| c.is_finite())
            && s.slack >= 0.0
            && s.slack.is_finite()
    };
    if let Some(k) = subpatches.iter().position(|s| !sane(s)) {
        return Err(CacheMiss::Invalid(format!("sub-patch {k} has a range, cone or corner out of bounds")));
    }
    let root_leaf = r.u32("root leaf")?;
    let nr = r.count(4, "references")?;
    let refs: Vec<u32> = r.records(nr, 4, "references")?.map(|b| u32_at(b, 0)).collect();
    let bad_ref = |x: u32| {
        if x & TRIANGLE_BIT != 0 { (x & !TRIANGLE_BIT) as usize >= triangles } else { x as usize >= n }
    };
    if let Some(x) = refs.iter().find(|&&x| bad_ref(x)) {
        return Err(CacheMiss::Invalid(format!("reference {x:#x} is out of range")));
    }
    let nn = r.count(NODE_BYTES, "nodes")?;
    if nn != nodes {
        return Err(CacheMiss::Invalid(format!("{nn} nodes, {nodes} counted")));
    }
    let lanes = |b: &[u8], k: usize| Vec4::new(f32_at(b, k), f32_at(b, k + 4), f32_at(b, k + 8), f32_at(b, k + 12));
    let quad = |b: &[u8], k: usize| [u32_at(b, k), u32_at(b, k + 4), u32_at(b, k + 8), u32_at(b, k + 12)];
    let node_list: Vec<Node4> = r
        .records(nn, NODE_BYTES, "nodes")?
        .map(|b| Node4 { planes: std::array::from_fn(|k| lanes(b, 16 * k)), index: quad(b, 96), count: quad(b, 112) })
        .collect();
    let bvh = Bvh4::from_parts(node_list, refs, root_leaf).map_err(CacheMiss::Invalid)?;
    let mut trim_counts = [0usize; 4];
    for c in trim_counts.iter_mut() {
        *c = r.u64("trim counts")? as usize;
    }
    let (area_before, area_after) = (r.f64("trim areas")?, r.f64("trim areas")?);
    r.finish()?;
    let mut trims = PreparedTrims::build(&scene.trim_surfaces, &scene.patch_trims, patches, trim);
    let t = &mut trims.stats;
    [t.trimmed_subpatches, t.culled_subpatches, t.shrunk_subpatches, t.culled_patches] = trim_counts;
    (t.box_area_before, t.box_area_after) = (area_before, area_after);
    let stats =
        BuildStats { patches, subpatches: n, triangles, nodes, depth, split_seconds, bvh_seconds, memory_bytes };
    let patch_list: Vec<Patch> = scene.patches.iter().map(|p| p.patch.clone()).collect();
    let nets = super::restricted_nets(&patch_list, &subpatches);
    let derived = Derived { patch_diag, subpatches, nets, bvh, bounds, stats };
    let triangle_list: Vec<Triangle> = scene.triangles.iter().map(|t| t.tri).collect();
    Ok(TraceScene::assemble(scene, settings, patch_list, triangle_list, derived, trims))
}

fn f64_at(b: &[u8], k: usize) -> f64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[k..k + 8]);
    f64::from_le_bytes(a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bezier_patch::BezierPatch;
    use crate::math::Ray;
    use crate::scene::ScenePatch;
    use glam::DVec3;

    fn scene() -> Geometry {
        let mut patches = Vec::new();
        for k in 0..40 {
            let cp: [DVec3; 16] = std::array::from_fn(|i| {
                let (x, y) = ((i % 4) as f64 / 3.0, (i / 4) as f64 / 3.0);
                DVec3::new(x + k as f64, y, ((x - 0.5) * (y - 0.5) * 4.0 + k as f64 * 0.1).sin())
            });
            patches.push(ScenePatch { patch: BezierPatch::new(cp).into(), material: 0 });
        }
        Geometry { patches, ..Default::default() }
    }

    #[test]
    fn a_build_read_back_traces_as_built_and_damage_is_a_miss() {
        let (s, g, t) = (scene(), GeometrySettings::default(), TrimBuildSettings::default());
        let built = TraceScene::build_with_trims(&s, &g, &t);
        let k = key(&s, &g, &t);
        let bytes = encode(&built, k);
        let read = decode(&bytes, k, &s, &g, &t).expect("decodes");
        assert_eq!(read.stats, built.stats);
        assert_eq!(read.subpatches, built.subpatches);
        let mut hits = 0;
        for i in 0..500 {
            let o = DVec3::new(i as f64 * 0.081 - 1.0, 0.37, 3.0);
            let ray = Ray::new(o, DVec3::new(0.3, 0.1, -1.0));
            let h = built.intersect(&ray);
            assert_eq!(read.intersect(&ray), h, "ray {i}");
            hits += h.is_some() as usize;
        }
        assert!(hits > 400, "{hits} of 500 rays hit");
        // Another scene, other settings, another version, a flipped byte, a cut: misses.
        let mut moved = s.clone();
        moved.patches.truncate(39);
        assert_ne!(key(&moved, &g, &t), k);
        let coarse = GeometrySettings { bvh: crate::accel::bvh::BvhSettings { max_leaf: 8, ..g.bvh }, ..g };
        assert_ne!(key(&s, &coarse, &t), k);
        assert!(matches!(decode(&bytes, k ^ 1, &s, &g, &t), Err(CacheMiss::Key)));
        let mut v = bytes.clone();
        v[8] ^= 1;
        assert!(matches!(decode(&v, k, &s, &g, &t), Err(CacheMiss::Version(_))));
        for at in [40, bytes.len() / 2, bytes.len() - 1] {
            let mut v = bytes.clone();
            v[at] ^= 0x10;
            assert!(matches!(decode(&v, k, &s, &g, &t), Err(CacheMiss::Hash)), "flipped byte {at}");
        }
        for len in [0, 7, 20, 100, bytes.len() - 1] {
            assert!(decode(&bytes[..len], k, &s, &g, &t).is_err(), "cut at {len}");
        }
    }

    #[test]
    fn indices_out_of_range_are_refused_even_under_a_good_hash() {
        let (s, g, t) = (scene(), GeometrySettings::default(), TrimBuildSettings::default());
        let mut built = TraceScene::build_with_trims(&s, &g, &t);
        let k = key(&s, &g, &t);
        built.bvh.refs[0] = 1 << 20;
        let e = decode(&encode(&built, k), k, &s, &g, &t).err().expect("refused");
        assert!(e.to_string().contains("reference 0x100000 is out of range"), "{e}");
        let mut built = TraceScene::build_with_trims(&s, &g, &t);
        built.subpatches[3].patch = 99;
        let e = decode(&encode(&built, k), k, &s, &g, &t).err().expect("refused");
        assert!(e.to_string().contains("patch 99 of 40"), "{e}");
        let mut built = TraceScene::build_with_trims(&s, &g, &t);
        built.subpatches[5].u1 = f32::NAN;
        let e = decode(&encode(&built, k), k, &s, &g, &t).err().expect("refused");
        assert!(e.to_string().contains("sub-patch 5 has a range"), "{e}");
        let mut built = TraceScene::build_with_trims(&s, &g, &t);
        built.bvh.nodes[1].index[0] = 0;
        built.bvh.nodes[1].count[0] = 0;
        let e = decode(&encode(&built, k), k, &s, &g, &t).err().expect("refused");
        assert!(e.to_string().contains("node 1 child 0"), "{e}");
    }
}
