//! The one binary encoding of what crosses to a worker process or lands in a cache file:
//! serde's derived field lists in postcard's compact format (varint integers, little-endian
//! floats, texels as `f32`), so that encoding and decoding are symmetric by construction and a
//! new field cannot be dropped on the way to a worker.
//!
//! Types with invariants decode through their checked constructors (rational patches, trim
//! segments, maps, textures, BTFs in their own file format); what refers across the scene
//! (material, trim and BTF indices, radiometric ranges) is checked by [`Scene::validate`].
//! A truncated or malicious buffer is an error, never a panic; serde pre-allocates at most a
//! bounded amount for a claimed length.

use std::sync::Arc;

use glam::{DVec2, DVec4, Vec3};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::environment::EnvMap;
use crate::geometry::rational_patch::{RationalPatch, RationalPatchError};
use crate::material::texture::Texture;
use crate::scene::{Environment, Scene, Shading};
use crate::session::wire::WireError;
use crate::trim::TrimSegment;

/// `value`'s bytes.
pub fn encode<T: Serialize + ?Sized>(value: &T) -> Vec<u8> {
    // The types encoded here are plain data of known lengths: postcard cannot refuse them.
    postcard::to_allocvec(value).expect("plain data encodes")
}

/// A `T` from all of `bytes` (`what` names it in errors).
pub fn decode<T: DeserializeOwned>(bytes: &[u8], what: &'static str) -> Result<T, WireError> {
    REFUSED.with(|m| m.borrow_mut().take());
    let (value, rest) = postcard::take_from_bytes(bytes).map_err(|e| {
        let reason = match e {
            postcard::Error::SerdeDeCustom => REFUSED.with(|m| m.borrow_mut().take()).unwrap_or_else(|| e.to_string()),
            postcard::Error::DeserializeUnexpectedEnd => "the bytes end early".into(),
            e => e.to_string(),
        };
        WireError::Rejected { what, reason }
    })?;
    match rest.len() {
        0 => Ok(value),
        n => Err(WireError::Trailing(n)),
    }
}

thread_local! {
    static REFUSED: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Notes why a checked constructor refused a decoded value (postcard's error keeps no
/// message), for [`decode`] to report.
fn refused<T, E: std::fmt::Display>(r: Result<T, E>) -> Result<T, E> {
    if let Err(e) = &r {
        REFUSED.with(|m| *m.borrow_mut() = Some(e.to_string()));
    }
    r
}

/// The whole scene.
pub fn encode_scene(s: &Scene) -> Vec<u8> {
    encode(s)
}

/// The scene back from [`encode_scene`]'s bytes (not validated: call [`Scene::validate`]).
pub fn decode_scene(bytes: &[u8]) -> Result<Scene, WireError> {
    decode(bytes, "scene")
}

/// A scene's shading alone: what a shading edit sends to a worker that has the geometry built.
pub fn encode_shading(s: &Shading) -> Vec<u8> {
    encode(s)
}

pub fn decode_shading(bytes: &[u8]) -> Result<Shading, WireError> {
    decode(bytes, "shading")
}

/// [`RationalPatch`] as encoded, checked by [`RationalPatch::new`] on the way in.
#[derive(Deserialize)]
pub struct RationalNet {
    deg: [usize; 2],
    cp: Vec<DVec4>,
}

impl TryFrom<RationalNet> for RationalPatch {
    type Error = RationalPatchError;
    fn try_from(n: RationalNet) -> Result<Self, Self::Error> {
        refused(RationalPatch::new(n.deg, n.cp))
    }
}

/// [`TrimSegment`] as encoded: 2 to `MAX_DEGREE + 1` points, positive weights or none.
#[derive(Deserialize)]
pub struct SegmentNet {
    p: Vec<DVec2>,
    w: Vec<f64>,
}

impl TryFrom<SegmentNet> for TrimSegment {
    type Error = &'static str;
    fn try_from(n: SegmentNet) -> Result<Self, Self::Error> {
        let s = if n.w.is_empty() { TrimSegment::from_points(&n.p) } else { TrimSegment::rational(&n.p, &n.w) };
        refused(s.ok_or("a trim segment needs 2 to 16 points and a positive, finite weight for each or none"))
    }
}

/// [`EnvMap`] as encoded, checked by [`EnvMap::new`].
#[derive(Deserialize)]
pub struct EnvMapData {
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
    rotation: f64,
    intensity: f32,
}

impl TryFrom<EnvMapData> for EnvMap {
    type Error = &'static str;
    fn try_from(d: EnvMapData) -> Result<Self, Self::Error> {
        let mut map =
            refused(EnvMap::new(d.width, d.height, d.texels).ok_or("an environment map's size or texels are bad"))?;
        (map.rotation, map.intensity) = (d.rotation, d.intensity);
        Ok(map)
    }
}

/// [`Environment`] as encoded: its light distribution is rebuilt from the map.
#[derive(Deserialize)]
pub struct EnvironmentData {
    map: Arc<EnvMap>,
    samples: u32,
    visible: bool,
}

impl From<EnvironmentData> for Environment {
    fn from(d: EnvironmentData) -> Self {
        Environment { visible: d.visible, ..Environment::new(Arc::unwrap_or_clone(d.map), d.samples) }
    }
}

/// [`Texture`] as encoded, checked by [`Texture::new`].
#[derive(Deserialize)]
pub struct TextureData {
    file: String,
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
    scale: DVec2,
}

impl TryFrom<TextureData> for Texture {
    type Error = &'static str;
    fn try_from(d: TextureData) -> Result<Self, Self::Error> {
        refused(
            Texture::new(d.file, d.width, d.height, d.texels, d.scale)
                .ok_or("a texture's size, texels or scale are bad"),
        )
    }
}

/// BTFs in their own file format ([`crate::material::btf::file`]), checked on the way in.
pub mod btfs {
    use std::sync::Arc;

    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serializer};

    use crate::material::btf::Btf;
    use crate::material::btf::file;

    pub fn serialize<S: Serializer>(btfs: &[Arc<Btf>], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(btfs.iter().map(|b| file::encode(b)))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Arc<Btf>>, D::Error> {
        let raw: Vec<Vec<u8>> = Vec::deserialize(d)?;
        raw.iter().map(|b| super::refused(file::decode(b)).map(Arc::new).map_err(D::Error::custom)).collect()
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::camera::Camera;
    use crate::geometry::bezier_patch::BezierPatch;
    use crate::geometry::subpatch::Subdivision;
    use crate::geometry::triangle::Triangle;
    use crate::material::bsdf::Bsdf;
    use crate::material::btf::Scheme;
    use crate::material::btf::surface::BtfMapping;
    use crate::scene::{ClipPlane, Light, Material, ScenePatch, SceneTriangle};
    use crate::session::wire::content_hash;
    use crate::trace_scene::GeometrySettings;
    use crate::trim::{PatchTrim, TrimLoop, TrimSurface};

    fn sample_scene() -> Scene {
        let cp = std::array::from_fn(|k| DVec3::new((k % 4) as f64, (k / 4) as f64, 0.1 * k as f64));
        let net = (0..12).map(|k| DVec4::new(k as f64, (k / 4) as f64, 1.0, 1.0 + 0.1 * k as f64)).collect();
        let rational = RationalPatch::new([3, 2], net).expect("a rational net");
        let map = EnvMap::new(2, 1, vec![Vec3::ONE, Vec3::new(4.0, 2.0, 1.0)]).expect("a map");
        Scene {
            geometry: Arc::new(crate::scene::Geometry {
                patches: vec![
                    ScenePatch { patch: BezierPatch::new(cp).into(), material: 1 },
                    ScenePatch { patch: rational.into(), material: 0 },
                ],
                triangles: vec![SceneTriangle {
                    tri: Triangle { v: [DVec3::ZERO, DVec3::X, DVec3::Y] },
                    normals: Some([DVec3::Z; 3]),
                    uv: Some([DVec2::ZERO, DVec2::X, DVec2::Y]),
                    material: 0,
                }],
                trim_surfaces: vec![TrimSurface {
                    loops: vec![TrimLoop {
                        segments: vec![
                            TrimSegment::line(DVec2::ZERO, DVec2::X),
                            TrimSegment::rational(&[DVec2::X, DVec2::ONE, DVec2::Y], &[1.0, 0.5, 1.0]).expect("an arc"),
                        ],
                    }],
                }],
                patch_trims: vec![PatchTrim {
                    patch: 0,
                    surface: 0,
                    s: [0.0, 1.0],
                    t: [0.0, 2.0],
                    angular: [false, true],
                }],
                ..Default::default()
            }),
            shading: Shading {
                materials: vec![
                    Material::default(),
                    Material {
                        name: "red".into(),
                        texture: Texture::new("wood.png".into(), 2, 1, vec![Vec3::ONE, Vec3::X], DVec2::new(2.0, 3.0)),
                        ..Material::default()
                    },
                ],
                lights: vec![Light::Point { position: DVec3::ONE, intensity: DVec3::splat(2.0) }],
                clip_planes: vec![ClipPlane { point: DVec3::new(0.5, 0.0, 0.0), normal: -DVec3::X }],
                environment: Some(Environment::new(map, 4)),
                ..Default::default()
            },
            camera: Some(Camera::look_at(DVec3::Z * 5.0, DVec3::ZERO, DVec3::Y, 30.0)),
        }
    }

    /// Environments compare by map and sample count (the distribution is derived).
    fn same(a: &Scene, b: &Scene) -> bool {
        let env = |s: &Scene| s.shading.environment.as_ref().map(|e| (e.map.clone(), e.samples));
        a.geometry == b.geometry
            && a.camera == b.camera
            && env(a) == env(b)
            && a.shading.materials == b.shading.materials
            && a.shading.lights == b.shading.lights
            && a.shading.clip_planes == b.shading.clip_planes
            && a.shading.btfs == b.shading.btfs
    }

    #[test]
    fn scene_round_trips_exactly() {
        let s = sample_scene();
        let back = decode_scene(&encode_scene(&s)).expect("decodes");
        assert!(same(&s, &back), "{back:?}");
        // Texels travel as f32: 12 bytes each.
        let mut without = s.clone();
        without.shading.environment = None;
        assert!(encode_scene(&s).len() - encode_scene(&without).len() < 2 * 12 + 32);
    }

    #[test]
    fn btf_materials_reach_the_workers_intact() {
        use crate::material::btf::{CompressSettings, MaterialKind, generate};
        let mut s = sample_scene();
        let settings = CompressSettings { clusters: 1, components: 1, iterations: 1, reassign: 1 };
        s.shading.btfs = vec![Arc::new(generate(MaterialKind::Flat, 1, &settings))];
        let mapping = BtfMapping { scale: 4.0, rotation: 0.5, scheme: Scheme::Barycentric };
        s.shading.materials[1].bsdf = Bsdf::Btf { btf: 0, mapping };
        let bytes = encode_scene(&s);
        assert!(same(&decode_scene(&bytes).expect("decodes"), &s));
        for n in [bytes.len() - 1, bytes.len() - 9, bytes.len() / 2] {
            assert!(decode_scene(&bytes[..n]).is_err(), "prefix of {n} bytes decoded");
        }
        let shading = decode_shading(&encode_shading(&s.shading)).expect("shading decodes");
        assert_eq!(shading.btfs, s.shading.btfs);
    }

    #[test]
    fn every_truncation_is_an_error_not_a_panic() {
        let bytes = encode_scene(&sample_scene());
        for n in 0..bytes.len() {
            assert!(decode_scene(&bytes[..n]).is_err(), "prefix of {n} bytes decoded");
        }
        let mut long = bytes.clone();
        long.push(0);
        assert_eq!(decode_scene(&long).err(), Some(WireError::Trailing(1)));
    }

    #[test]
    fn a_huge_count_is_refused_before_allocating() {
        // A varint claiming 2^62 patches, then nothing.
        let bytes = encode(&(1u64 << 62));
        assert!(decode_scene(&bytes).is_err());
    }

    #[test]
    fn bad_nets_maps_and_segments_are_refused() {
        let s = sample_scene();
        let mut bad = s.clone();
        let Some(crate::geometry::patch::Patch::Rational(r)) =
            bad.geometry_mut().patches.get_mut(1).map(|p| &mut p.patch)
        else {
            panic!("the rational patch")
        };
        r.cp[3].w = -1.0;
        let e = decode_scene(&encode_scene(&bad)).expect_err("a negative weight");
        assert!(e.to_string().contains("weight"), "{e}");
        let mut bad = s.clone();
        bad.geometry_mut().trim_surfaces[0].loops[0].segments[0].p.truncate(1);
        let e = decode_scene(&encode_scene(&bad)).expect_err("a one-point segment");
        assert!(e.to_string().contains("trim segment needs 2 to 16 points"), "{e}");
        let mut bad = s;
        if let Some(e) = &mut bad.shading.environment {
            Arc::make_mut(&mut e.map).texels.pop();
        }
        assert!(decode_scene(&encode_scene(&bad)).is_err(), "a map short of a texel");
    }

    #[test]
    fn geometry_settings_round_trip() {
        let g = GeometrySettings { subdivision: Subdivision::Fixed { level: 3 }, ..Default::default() };
        let bytes = encode(&(g, GeometrySettings::default()));
        assert_eq!(decode(&bytes, "settings"), Ok((g, GeometrySettings::default())));
    }

    #[test]
    fn content_hash_sees_every_byte() {
        let a = encode_scene(&sample_scene());
        let mut b = a.clone();
        let k = b.len() - 3;
        b[k] ^= 1;
        assert_ne!(content_hash(&a), content_hash(&b));
        assert_eq!(content_hash(&a), content_hash(&a.clone()));
    }
}
