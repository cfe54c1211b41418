//! The renderer's own types in the worker protocol's binary encoding: [`Scene`] (patches,
//! triangles, materials, lights, camera, background, trims), [`Camera`] and
//! [`GeometrySettings`].
//!
//! The encodings destructure each type exhaustively: a new field in `Scene` or the settings is
//! a compile error here, so it cannot be silently dropped on the way to a worker (which would
//! make the worker's image differ).
//!
//! Over 600 lines because it is one field list per type, written out twice (encode and decode).

use glam::{DVec3, DVec4};

use crate::accel::bvh::BvhSettings;
use crate::camera::Camera;
use crate::environment::EnvMap;
use crate::geometry::bezier_patch::BezierPatch;
use crate::geometry::patch::Patch;
use crate::geometry::rational_patch::RationalPatch;
use crate::geometry::subpatch::Subdivision;
use crate::geometry::triangle::Triangle;
use crate::intersect::IntersectSettings;
use crate::material::bsdf::Bsdf;
use crate::material::btf::Scheme;
use crate::material::btf::file as btf_file;
use crate::material::btf::surface::BtfMapping;
use crate::material::texture::Texture;
use crate::scene::{ClipPlane, Environment, Geometry, Light, Material, Scene, ScenePatch, SceneTriangle, Shading};
use crate::trace_scene::GeometrySettings;
use crate::trim::{PatchTrim, TrimLoop, TrimSegment, TrimSurface};

use super::wire::{WireError, WireReader, WireWriter};

pub fn put_camera(w: &mut WireWriter, c: &Camera) {
    let Camera { eye, target, up, fov_y } = *c;
    w.dvec3(eye);
    w.dvec3(target);
    w.dvec3(up);
    w.f64(fov_y);
}

pub fn get_camera(r: &mut WireReader) -> Result<Camera, WireError> {
    Ok(Camera { eye: r.dvec3("camera")?, target: r.dvec3("camera")?, up: r.dvec3("camera")?, fov_y: r.f64("camera")? })
}

pub fn put_geometry_settings(w: &mut WireWriter, g: &GeometrySettings) {
    let GeometrySettings { subdivision, intersect, bvh } = *g;
    match subdivision {
        Subdivision::Flatness { tolerance, max_cone_degrees, max_depth } => {
            w.u8(0);
            w.f64(tolerance);
            w.f64(max_cone_degrees);
            w.u32(max_depth);
        }
        Subdivision::Fixed { level } => {
            w.u8(1);
            w.u32(level);
        }
    }
    let IntersectSettings { newton_tolerance, newton_max_steps, edge_margin, robust_only } = intersect;
    w.f64(newton_tolerance);
    w.u32(newton_max_steps);
    w.f64(edge_margin);
    w.u8(robust_only as u8);
    let BvhSettings { max_leaf, prim_cost, bins } = bvh;
    w.u64(max_leaf as u64);
    w.f64(prim_cost);
    w.u64(bins as u64);
}

pub fn get_geometry_settings(r: &mut WireReader) -> Result<GeometrySettings, WireError> {
    let subdivision = match r.u8("subdivision kind")? {
        0 => Subdivision::Flatness {
            tolerance: r.f64("subdivision")?,
            max_cone_degrees: r.f64("subdivision")?,
            max_depth: r.u32("subdivision")?,
        },
        1 => Subdivision::Fixed { level: r.u32("subdivision")?.min(12) },
        k => return Err(WireError::Invalid { what: "subdivision kind", value: k as u64 }),
    };
    let intersect = IntersectSettings {
        newton_tolerance: r.f64("intersect settings")?,
        newton_max_steps: r.u32("intersect settings")?,
        edge_margin: r.f64("intersect settings")?,
        robust_only: r.bool("intersect settings")?,
    };
    let bvh = BvhSettings {
        max_leaf: r.u64("bvh settings")?.clamp(1, 64) as usize,
        prim_cost: r.f64("bvh settings")?,
        bins: r.u64("bvh settings")?.clamp(2, 256) as usize,
    };
    Ok(GeometrySettings { subdivision, intersect, bvh })
}

fn put_material(w: &mut WireWriter, m: &Material) {
    let Material { name, bsdf, texture } = m;
    w.str(name);
    match *bsdf {
        Bsdf::Phong { diffuse, specular, shininess } => {
            w.u8(1);
            w.dvec3(diffuse);
            w.dvec3(specular);
            w.f64(shininess);
        }
        Bsdf::CarPaint { base, flake, flake_shininess, coat_ior } => {
            w.u8(2);
            w.dvec3(base);
            w.dvec3(flake);
            w.f64(flake_shininess);
            w.f64(coat_ior);
        }
        Bsdf::Glass { ior, tint, thin } => {
            w.u8(3);
            w.f64(ior);
            w.dvec3(tint);
            w.u8(thin as u8);
        }
        Bsdf::Mirror { tint } => {
            w.u8(4);
            w.dvec3(tint);
        }
        Bsdf::Btf { btf, mapping: BtfMapping { scale, rotation, scheme } } => {
            w.u8(5);
            w.u32(btf);
            w.f64(scale);
            w.f64(rotation);
            w.u8(Scheme::ALL.iter().position(|&s| s == scheme).unwrap_or(0) as u8);
        }
    }
    put_texture(w, texture);
}

fn put_texture(w: &mut WireWriter, t: &Option<Texture>) {
    let Some(Texture { file, width, height, texels, scale }) = t else {
        w.u8(0);
        return;
    };
    w.u8(1);
    w.str(file);
    w.u32(*width);
    w.u32(*height);
    w.f64(scale.x);
    w.f64(scale.y);
    w.u64(texels.len() as u64);
    texels.iter().for_each(|t| w.vec3(*t));
}

fn get_texture(r: &mut WireReader) -> Result<Option<Texture>, WireError> {
    if !r.bool("texture flag")? {
        return Ok(None);
    }
    let file = r.str("texture file")?;
    let (width, height) = (r.u32("texture")?, r.u32("texture")?);
    let scale = glam::DVec2::new(r.f64("texture scale")?, r.f64("texture scale")?);
    let n = r.count(12, "texture texels")?;
    let mut texels = Vec::with_capacity(n);
    for _ in 0..n {
        texels.push(r.vec3("texture texel")?);
    }
    Texture::new(file, width, height, texels, scale)
        .map(Some)
        .ok_or(WireError::Invalid { what: "texture size", value: n as u64 })
}

fn get_bsdf(r: &mut WireReader) -> Result<Bsdf, WireError> {
    Ok(match r.u8("bsdf kind")? {
        1 => Bsdf::Phong { diffuse: r.dvec3("bsdf")?, specular: r.dvec3("bsdf")?, shininess: r.f64("bsdf")? },
        2 => Bsdf::CarPaint {
            base: r.dvec3("bsdf")?,
            flake: r.dvec3("bsdf")?,
            flake_shininess: r.f64("bsdf")?,
            coat_ior: r.f64("bsdf")?,
        },
        3 => Bsdf::Glass { ior: r.f64("bsdf")?, tint: r.dvec3("bsdf")?, thin: r.bool("bsdf")? },
        4 => Bsdf::Mirror { tint: r.dvec3("bsdf")? },
        5 => {
            let (btf, scale, rotation) = (r.u32("bsdf")?, r.f64("bsdf")?, r.f64("bsdf")?);
            let k = r.u8("btf scheme")?;
            let scheme =
                *Scheme::ALL.get(k as usize).ok_or(WireError::Invalid { what: "btf scheme", value: k as u64 })?;
            Bsdf::Btf { btf, mapping: BtfMapping { scale, rotation, scheme } }
        }
        k => return Err(WireError::Invalid { what: "bsdf kind", value: k as u64 }),
    })
}

fn put_environment(w: &mut WireWriter, e: &Option<Environment>) {
    let Some(e) = e else {
        w.u8(0);
        return;
    };
    w.u8(1);
    let EnvMap { width, height, texels, rotation, intensity } = &*e.map;
    w.u32(*width);
    w.u32(*height);
    w.f64(*rotation);
    w.f64(*intensity as f64);
    w.u32(e.samples);
    w.u64(texels.len() as u64);
    for t in texels {
        w.dvec3(t.as_dvec3());
    }
}

fn get_environment(r: &mut WireReader) -> Result<Option<Environment>, WireError> {
    if !r.bool("environment flag")? {
        return Ok(None);
    }
    let (width, height) = (r.u32("environment")?, r.u32("environment")?);
    let (rotation, intensity, samples) = (r.f64("environment")?, r.f64("environment")? as f32, r.u32("environment")?);
    let n = r.count(24, "environment texels")?;
    if n as u64 != width as u64 * height as u64 {
        return Err(WireError::Invalid { what: "environment size", value: n as u64 });
    }
    let mut texels = Vec::with_capacity(n);
    for _ in 0..n {
        texels.push(r.dvec3("environment texel")?.as_vec3());
    }
    let mut map =
        EnvMap::new(width, height, texels).ok_or(WireError::Invalid { what: "environment map", value: n as u64 })?;
    map.rotation = rotation;
    map.intensity = intensity;
    Ok(Some(Environment::new(map, samples)))
}

fn put_light(w: &mut WireWriter, l: &Light) {
    match *l {
        Light::Directional { towards, intensity } => {
            w.u8(0);
            w.dvec3(towards);
            w.dvec3(intensity);
        }
        Light::Point { position, intensity } => {
            w.u8(1);
            w.dvec3(position);
            w.dvec3(intensity);
        }
    }
}

/// A patch: tag 0 and 16 points (bicubic), or tag 1, the degrees and the homogeneous net.
pub(crate) fn put_patch(w: &mut WireWriter, p: &Patch) {
    match p {
        Patch::Bicubic(b) => {
            w.u8(0);
            b.cp.iter().for_each(|c| w.dvec3(*c));
        }
        Patch::Rational(r) => {
            w.u8(1);
            w.u8(r.deg[0] as u8);
            w.u8(r.deg[1] as u8);
            r.cp.iter().for_each(|h| h.to_array().into_iter().for_each(|c| w.f64(c)));
        }
    }
}

fn get_patch(r: &mut WireReader) -> Result<Patch, WireError> {
    match r.u8("patch kind")? {
        0 => {
            let mut cp = [DVec3::ZERO; 16];
            for c in cp.iter_mut() {
                *c = r.dvec3("patch")?;
            }
            Ok(BezierPatch::new(cp).into())
        }
        1 => {
            let deg = [r.u8("patch degree")? as usize, r.u8("patch degree")? as usize];
            let n = (deg[0] + 1) * (deg[1] + 1);
            let mut cp = Vec::with_capacity(n);
            for _ in 0..n {
                cp.push(DVec4::new(r.f64("patch")?, r.f64("patch")?, r.f64("patch")?, r.f64("patch")?));
            }
            // Degrees and weights checked here: a bad net is no patch.
            RationalPatch::new(deg, cp)
                .map(Patch::from)
                .map_err(|e| WireError::Rejected { what: "rational patch", reason: e.to_string() })
        }
        k => Err(WireError::Invalid { what: "patch kind", value: k as u64 }),
    }
}

/// The whole scene as bytes.
pub fn encode_scene(s: &Scene) -> Vec<u8> {
    let Scene { geometry, shading, camera } = s;
    let Geometry {
        patches,
        triangles,
        trim_surfaces,
        patch_trims,
        // Names and provenance are the workbench's: workers only render.
        parts: _,
        origins: _,
    } = &**geometry;

    let mut w = WireWriter { buf: Vec::with_capacity(64 + patches.len() * 388 + triangles.len() * 150) };
    w.u64(patches.len() as u64);
    for p in patches {
        let ScenePatch { patch, material } = p;
        put_patch(&mut w, patch);
        w.u32(*material);
    }
    w.u64(triangles.len() as u64);
    for t in triangles {
        let SceneTriangle { tri, normals, uv, material } = t;
        tri.v.iter().for_each(|v| w.dvec3(*v));
        match normals {
            Some(n) => {
                w.u8(1);
                n.iter().for_each(|v| w.dvec3(*v));
            }
            None => w.u8(0),
        }
        match uv {
            Some(uv) => {
                w.u8(1);
                uv.iter().for_each(|t| t.to_array().into_iter().for_each(|c| w.f64(c)));
            }
            None => w.u8(0),
        }
        w.u32(*material);
    }
    match camera {
        Some(c) => {
            w.u8(1);
            put_camera(&mut w, c);
        }
        None => w.u8(0),
    }
    put_trims(&mut w, trim_surfaces, patch_trims);
    put_shading(&mut w, shading);
    w.buf
}

/// A scene's shading alone (materials, lights, background and ambient, environment, cutting
/// planes, BTFs), the tail of [`encode_scene`]: what a shading edit sends to a worker that has
/// the geometry built ([`decode_shading_into`]).
pub fn encode_shading(s: &Scene) -> Vec<u8> {
    let mut w = WireWriter::default();
    put_shading(&mut w, &s.shading);
    w.buf
}

fn put_shading(w: &mut WireWriter, shading: &Shading) {
    let Shading {
        materials,
        lights,
        background,
        ambient,
        environment,
        // Variants are applied to `materials` before a scene is sent.
        variants: _,
        clip_planes,
        btfs,
    } = shading;
    w.u64(materials.len() as u64);
    materials.iter().for_each(|m| put_material(w, m));
    w.u64(lights.len() as u64);
    lights.iter().for_each(|l| put_light(w, l));
    w.dvec3(*background);
    w.dvec3(*ambient);
    put_environment(w, environment);
    w.u64(clip_planes.len() as u64);
    for c in clip_planes {
        w.dvec3(c.point);
        w.dvec3(c.normal);
    }
    // BTFs in their own file format (checked on the way in).
    w.u64(btfs.len() as u64);
    btfs.iter().for_each(|b| w.bytes(&btf_file::encode(b)));
}

pub(crate) fn put_trims(w: &mut WireWriter, surfaces: &[TrimSurface], trims: &[PatchTrim]) {
    w.u64(surfaces.len() as u64);
    for TrimSurface { loops } in surfaces {
        w.u64(loops.len() as u64);
        for TrimLoop { segments } in loops {
            w.u64(segments.len() as u64);
            for s in segments {
                // Degree, then 1 and the weights for a rational segment, then the points.
                w.u8(s.degree() as u8);
                w.u8(s.is_rational() as u8);
                s.w.iter().for_each(|x| w.f64(*x));
                s.p.iter().for_each(|q| q.to_array().into_iter().for_each(|c| w.f64(c)));
            }
        }
    }
    w.u64(trims.len() as u64);
    for PatchTrim { patch, surface, s, t, angular } in trims {
        w.u32(*patch);
        w.u32(*surface);
        [s[0], s[1], t[0], t[1]].into_iter().for_each(|c| w.f64(c));
        w.u8(*angular as u8);
    }
}

fn get_trims(r: &mut WireReader) -> Result<(Vec<TrimSurface>, Vec<PatchTrim>), WireError> {
    let n = r.count(8, "trim surfaces")?;
    let mut surfaces = Vec::with_capacity(n);
    for _ in 0..n {
        let nl = r.count(8, "trim loops")?;
        let mut loops = Vec::with_capacity(nl);
        for _ in 0..nl {
            // The smallest segment: a line (degree, flag, two points).
            let ns = r.count(34, "trim segments")?;
            let mut segments = Vec::with_capacity(ns);
            for _ in 0..ns {
                let degree = r.u8("trim degree")? as usize;
                if !(1..=crate::trim::MAX_DEGREE).contains(&degree) {
                    return Err(WireError::Invalid { what: "trim degree", value: degree as u64 });
                }
                let rational = r.u8("trim kind")? != 0;
                let w = if rational {
                    (0..=degree).map(|_| r.f64("trim weight")).collect::<Result<Vec<_>, _>>()?
                } else {
                    Vec::new()
                };
                let mut p = Vec::with_capacity(degree + 1);
                for _ in 0..=degree {
                    p.push(glam::DVec2::new(r.f64("trim point")?, r.f64("trim point")?));
                }
                let s = if rational { TrimSegment::rational(&p, &w) } else { TrimSegment::from_points(&p) };
                segments.push(
                    s.ok_or(WireError::Rejected { what: "trim segment", reason: "a weight is not positive".into() })?,
                );
            }
            loops.push(TrimLoop { segments });
        }
        surfaces.push(TrimSurface { loops });
    }
    let n = r.count(40, "patch trims")?;
    let mut trims = Vec::with_capacity(n);
    for _ in 0..n {
        let (patch, surface) = (r.u32("patch trim")?, r.u32("patch trim")?);
        let (s0, s1, t0, t1) = (r.f64("patch trim")?, r.f64("patch trim")?, r.f64("patch trim")?, r.f64("patch trim")?);
        let angular = r.u8("patch trim")? != 0;
        trims.push(PatchTrim { patch, surface, s: [s0, s1], t: [t0, t1], angular });
    }
    Ok((surfaces, trims))
}

/// The scene back from [`encode_scene`]'s bytes (not validated: call [`Scene::validate`]).
pub fn decode_scene(bytes: &[u8]) -> Result<Scene, WireError> {
    let mut r = WireReader::new(bytes);
    // The smallest patch: a rational bilinear (tag, degrees, 4 points, material).
    let n = r.count(3 + 4 * 32 + 4, "patches")?;
    let mut patches = Vec::with_capacity(n);
    for _ in 0..n {
        patches.push(ScenePatch { patch: get_patch(&mut r)?, material: r.u32("patch material")? });
    }
    let n = r.count(3 * 24 + 5, "triangles")?;
    let mut triangles = Vec::with_capacity(n);
    for _ in 0..n {
        let tri = Triangle { v: [r.dvec3("triangle")?, r.dvec3("triangle")?, r.dvec3("triangle")?] };
        let normals = if r.bool("triangle normals")? {
            Some([r.dvec3("triangle normals")?, r.dvec3("triangle normals")?, r.dvec3("triangle normals")?])
        } else {
            None
        };
        let uv = if r.bool("triangle uv")? {
            let mut t = [glam::DVec2::ZERO; 3];
            for p in t.iter_mut() {
                *p = glam::DVec2::new(r.f64("triangle uv")?, r.f64("triangle uv")?);
            }
            Some(t)
        } else {
            None
        };
        triangles.push(SceneTriangle { tri, normals, uv, material: r.u32("triangle material")? });
    }
    let camera = if r.bool("camera flag")? { Some(get_camera(&mut r)?) } else { None };
    let (trim_surfaces, patch_trims) = get_trims(&mut r)?;
    // Parts, origins and variants stay empty: they are not sent (see `encode_scene`).
    let geometry = Geometry { patches, triangles, trim_surfaces, patch_trims, ..Geometry::default() };
    let mut scene = Scene { geometry: std::sync::Arc::new(geometry), camera, ..Scene::default() };
    get_shading(&mut r, &mut scene)?;
    r.finish()?;
    Ok(scene)
}

/// Replaces `scene`'s shading with what [`encode_shading`] wrote.
pub fn decode_shading_into(bytes: &[u8], scene: &mut Scene) -> Result<(), WireError> {
    let mut r = WireReader::new(bytes);
    get_shading(&mut r, scene)?;
    r.finish()
}

fn get_shading(r: &mut WireReader, scene: &mut Scene) -> Result<(), WireError> {
    let n = r.count(8 + 2, "materials")?;
    let mut materials = Vec::with_capacity(n);
    for _ in 0..n {
        materials.push(Material { name: r.str("material name")?, bsdf: get_bsdf(r)?, texture: get_texture(r)? });
    }
    let n = r.count(49, "lights")?;
    let mut lights = Vec::with_capacity(n);
    for _ in 0..n {
        lights.push(match r.u8("light kind")? {
            0 => Light::Directional { towards: r.dvec3("light")?, intensity: r.dvec3("light")? },
            1 => Light::Point { position: r.dvec3("light")?, intensity: r.dvec3("light")? },
            k => return Err(WireError::Invalid { what: "light kind", value: k as u64 }),
        });
    }
    let background = r.dvec3("background")?;
    let ambient = r.dvec3("ambient")?;
    let environment = get_environment(r)?;
    let n = r.count(48, "clip planes")?;
    let mut clip_planes = Vec::with_capacity(n);
    for _ in 0..n {
        clip_planes.push(ClipPlane { point: r.dvec3("clip plane")?, normal: r.dvec3("clip plane")? });
    }
    let n = r.count(8, "btfs")?;
    let mut btfs = Vec::with_capacity(n);
    for k in 0..n {
        let b = btf_file::decode(r.bytes("btf")?).map_err(|_| WireError::Invalid { what: "btf", value: k as u64 })?;
        btfs.push(std::sync::Arc::new(b));
    }
    (scene.shading.materials, scene.shading.lights, scene.shading.background, scene.shading.ambient) =
        (materials, lights, background, ambient);
    (scene.shading.environment, scene.shading.clip_planes, scene.shading.btfs) = (environment, clip_planes, btfs);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::session::wire::content_hash;

    fn sample_scene() -> Scene {
        let cp = std::array::from_fn(|k| DVec3::new((k % 4) as f64, (k / 4) as f64, 0.1 * k as f64));
        Scene {
            geometry: std::sync::Arc::new(crate::scene::Geometry {
                patches: vec![ScenePatch { patch: BezierPatch::new(cp).into(), material: 1 }],
                triangles: vec![SceneTriangle {
                    tri: Triangle { v: [DVec3::ZERO, DVec3::X, DVec3::Y] },
                    normals: Some([DVec3::Z; 3]),
                    uv: Some([glam::DVec2::ZERO, glam::DVec2::X, glam::DVec2::Y]),
                    material: 0,
                }],
                trim_surfaces: vec![TrimSurface {
                    loops: vec![TrimLoop { segments: vec![TrimSegment::line(glam::DVec2::ZERO, glam::DVec2::X)] }],
                }],
                patch_trims: vec![PatchTrim { patch: 0, surface: 0, s: [0.0, 1.0], t: [0.0, 2.0], angular: true }],
                ..Default::default()
            }),
            shading: crate::scene::Shading {
                materials: vec![
                    Material::default(),
                    Material {
                        name: "red".into(),
                        texture: Texture::new(
                            "wood.png".into(),
                            2,
                            1,
                            vec![glam::Vec3::ONE, glam::Vec3::X],
                            glam::DVec2::new(2.0, 3.0),
                        ),
                        ..Material::default()
                    },
                ],
                lights: vec![Light::Point { position: DVec3::ONE, intensity: DVec3::splat(2.0) }],
                clip_planes: vec![ClipPlane { point: DVec3::new(0.5, 0.0, 0.0), normal: -DVec3::X }],
                ..Default::default()
            },
            camera: Some(Camera::look_at(DVec3::Z * 5.0, DVec3::ZERO, DVec3::Y, 30.0)),
        }
    }

    #[test]
    fn scene_round_trips_exactly() {
        let s = sample_scene();
        let bytes = encode_scene(&s);
        assert_eq!(decode_scene(&bytes), Ok(s));
    }

    #[test]
    fn btf_materials_reach_the_workers_intact() {
        use crate::material::btf::{CompressSettings, MaterialKind, generate};
        let mut s = sample_scene();
        let settings = CompressSettings { clusters: 1, components: 1, iterations: 1, reassign: 1 };
        s.shading.btfs = vec![std::sync::Arc::new(generate(MaterialKind::Flat, 1, &settings))];
        let mapping = BtfMapping { scale: 4.0, rotation: 0.5, scheme: Scheme::Barycentric };
        s.shading.materials[1].bsdf = Bsdf::Btf { btf: 0, mapping };
        let bytes = encode_scene(&s);
        assert_eq!(decode_scene(&bytes), Ok(s));
        for n in [bytes.len() - 1, bytes.len() - 9, bytes.len() / 2] {
            assert!(decode_scene(&bytes[..n]).is_err(), "prefix of {n} bytes decoded");
        }
    }

    #[test]
    fn every_truncation_is_an_error_not_a_panic() {
        let bytes = encode_scene(&sample_scene());
        for n in 0..bytes.len() {
            assert!(decode_scene(&bytes[..n]).is_err(), "prefix of {n} bytes decoded");
        }
        let mut long = bytes.clone();
        long.push(0);
        assert_eq!(decode_scene(&long), Err(WireError::Trailing(1)));
    }

    #[test]
    fn a_huge_count_is_refused_before_allocating() {
        let mut w = WireWriter::default();
        w.u64(u64::MAX / 2);
        assert!(matches!(decode_scene(&w.buf), Err(WireError::Truncated { .. })));
    }

    #[test]
    fn geometry_settings_round_trip() {
        let g = GeometrySettings { subdivision: Subdivision::Fixed { level: 3 }, ..Default::default() };
        let mut w = WireWriter::default();
        put_geometry_settings(&mut w, &g);
        put_geometry_settings(&mut w, &GeometrySettings::default());
        let mut r = WireReader::new(&w.buf);
        assert_eq!(get_geometry_settings(&mut r), Ok(g));
        assert_eq!(get_geometry_settings(&mut r), Ok(GeometrySettings::default()));
        assert!(r.finish().is_ok());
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
