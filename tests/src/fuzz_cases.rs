//! Fuzz harnesses shared by the fuzz targets (import/fuzz) and the tests that replay what
//! they found (data/fuzz/TARGET/).
//!
//! `ffbuild`: any payload as a scene's build file (`.ffbuild`, the split and BVH cache),
//! sealed with the right header so the checks after the hash are reached, for a small fixed
//! scene of trimmed and untrimmed patches and triangles; what decodes is traced. The first byte
//! chooses: even, the rest overwrites bytes of a real build's payload (pairs of a little-endian
//! u16 place and a value, so the fuzzer starts from a valid tree); odd, the rest is the
//! payload.

use std::sync::OnceLock;

use glam::{DVec2, DVec3};
use renderer::geometry::bezier_patch::BezierPatch;
use renderer::geometry::triangle::Triangle;
use renderer::math::Ray;
use renderer::scene::{Scene, ScenePatch, SceneTriangle};
use renderer::trace_scene::cache::{HEADER_BYTES, decode, encode, key, seal};
use renderer::trace_scene::{GeometrySettings, TraceScene};
use renderer::trim::prepared::TrimBuildSettings;
use renderer::trim::{PatchTrim, TrimLoop, TrimSurface};

struct Fixture {
    scene: Scene,
    key: u64,
    payload: Vec<u8>,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let mut scene = Scene::default();
        for k in 0..6 {
            let cp: [DVec3; 16] = std::array::from_fn(|i| {
                let (x, y) = ((i % 4) as f64 / 3.0, (i / 4) as f64 / 3.0);
                DVec3::new(x + k as f64, y, (x - 0.5) * (y - 0.5) * (k as f64 + 1.0))
            });
            scene.geometry_mut().patches.push(ScenePatch { patch: BezierPatch::new(cp).into(), material: 0 });
        }
        scene.geometry_mut().trim_surfaces.push(TrimSurface { loops: vec![TrimLoop::circle(DVec2::splat(0.5), 0.3)] });
        scene.geometry_mut().patch_trims.push(PatchTrim {
            patch: 2,
            surface: 0,
            s: [0.0, 1.0],
            t: [0.0, 1.0],
            angular: [false; 2],
        });
        for k in 0..2 {
            let z = -1.0 - k as f64;
            let tri = Triangle { v: [DVec3::new(0.0, 0.0, z), DVec3::new(6.0, 0.0, z), DVec3::new(0.0, 1.0, z)] };
            scene.geometry_mut().triangles.push(SceneTriangle { tri, normals: None, uv: None, material: 0 });
        }
        let (g, t) = (GeometrySettings::default(), TrimBuildSettings::default());
        let key = key(&scene, &g, &t);
        let payload = encode(&TraceScene::build_with_trims(&scene, &g, &t), key)[HEADER_BYTES..].to_vec();
        Fixture { scene, key, payload }
    })
}

/// One fuzz input (see the `ffbuild` target in import/fuzz): must never panic or hang.
pub fn ffbuild(data: &[u8]) {
    let f = fixture();
    let Some((&mode, rest)) = data.split_first() else { return };
    let payload = if mode % 2 == 0 {
        let mut p = f.payload.clone();
        for c in rest.chunks_exact(3) {
            let at = u16::from_le_bytes([c[0], c[1]]) as usize;
            if let Some(b) = p.get_mut(at) {
                *b = c[2];
            }
        }
        p
    } else {
        rest.to_vec()
    };
    let (g, t) = (GeometrySettings::default(), TrimBuildSettings::default());
    if let Ok(ts) = decode(&seal(&payload, f.key), f.key, &f.scene, &g, &t) {
        for i in 0..16 {
            let o = DVec3::new(i as f64 * 0.4 - 0.5, 0.4, 3.0);
            let ray = Ray::new(o, DVec3::new(0.1, 0.05, -1.0));
            let _ = ts.intersect(&ray);
            let _ = ts.occluded(&ray);
            let _ = ts.intersect_all(&ray);
        }
    }
}
