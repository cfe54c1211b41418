//! Shapes and references shared by the integration tests in `tests/tests/`: closed and
//! analytic bicubic surfaces whose intersections are known exactly.

pub mod fuzz_cases;

use glam::DVec3;
use renderer::geometry::bezier_patch::BezierPatch;
use renderer::scene::{Scene, ScenePatch};
use renderer::trace_scene::{GeometrySettings, TraceScene};

/// A scene of bare patches with the default material.
pub fn scene_of(patches: &[BezierPatch]) -> Scene {
    Scene::from(renderer::scene::Geometry {
        patches: patches.iter().map(|&patch| ScenePatch { patch: patch.into(), material: 0 }).collect(),
        ..Default::default()
    })
}

pub fn trace_scene(patches: &[BezierPatch]) -> TraceScene {
    TraceScene::build(&scene_of(patches), &GeometrySettings::default())
}

/// A closed surface of six bicubic patches: each cube face's 4 x 4 control grid pushed
/// towards the unit sphere. Adjacent faces share their boundary control points exactly, so
/// the surface is watertight; three patches meet at each cube corner.
pub fn blob() -> Vec<BezierPatch> {
    let push = |c: DVec3| c * 0.45 + c.normalize() * 0.55;
    let g = [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0];
    let mut out = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let mut cp = [DVec3::ZERO; 16];
            for j in 0..4 {
                for i in 0..4 {
                    let mut c = DVec3::ZERO;
                    c[axis] = sign;
                    c[(axis + 1) % 3] = g[i];
                    c[(axis + 2) % 3] = g[j];
                    cp[4 * j + i] = push(c);
                }
            }
            out.push(BezierPatch::new(cp));
        }
    }
    out
}

/// The paraboloid `z = x^2 + y^2` over `[-1, 1]^2`, exactly, as one bicubic patch:
/// `x(u) = 2u - 1`, and `x^2` in cubic Bernstein form has coefficients `1, -1/3, -1/3, 1`.
pub fn paraboloid() -> BezierPatch {
    let xs = [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0];
    let sq = [1.0, -1.0 / 3.0, -1.0 / 3.0, 1.0];
    let mut cp = [DVec3::ZERO; 16];
    for j in 0..4 {
        for i in 0..4 {
            cp[4 * j + i] = DVec3::new(xs[i], xs[j], sq[i] + sq[j]);
        }
    }
    BezierPatch::new(cp)
}

/// The hits of `o + t d` with the paraboloid over `[-1, 1]^2`, in order of `t > 0`, solved
/// in closed form.
pub fn paraboloid_hits(o: DVec3, d: DVec3) -> Vec<f64> {
    // (ox + t dx)^2 + (oy + t dy)^2 = oz + t dz
    let a = d.x * d.x + d.y * d.y;
    let b = 2.0 * (o.x * d.x + o.y * d.y) - d.z;
    let c = o.x * o.x + o.y * o.y - o.z;
    let mut ts = Vec::new();
    if a.abs() < 1e-300 {
        if b != 0.0 {
            ts.push(-c / b);
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            // Stable roots (Numerical Recipes 5.6).
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            ts.push(q / a);
            if q != 0.0 {
                ts.push(c / q);
            }
        }
    }
    let mut ts: Vec<f64> = ts
        .into_iter()
        .filter(|&t| {
            let p = o + d * t;
            t > 0.0 && p.x.abs() <= 1.0 && p.y.abs() <= 1.0
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    ts
}

/// A flat `n x n` grid of bilinear-as-bicubic patches over `[0, n]^2` in the plane `z = 0`.
pub fn flat_grid(n: usize) -> Vec<BezierPatch> {
    let mut out = Vec::new();
    for b in 0..n {
        for a in 0..n {
            let mut cp = [DVec3::ZERO; 16];
            for j in 0..4 {
                for i in 0..4 {
                    cp[4 * j + i] = DVec3::new(a as f64 + i as f64 / 3.0, b as f64 + j as f64 / 3.0, 0.0);
                }
            }
            out.push(BezierPatch::new(cp));
        }
    }
    out
}

/// A small deterministic generator for test inputs (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        (renderer::sampling::mix64(self.0) >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next_f64()
    }

    /// A uniform direction on the unit sphere.
    pub fn direction(&mut self) -> DVec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f64::consts::TAU);
        let r = (1.0 - z * z).sqrt();
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// A hit of the dense brute-force reference: ray parameter, point, parameters and the
/// cosine between ray and triangle normal.
#[derive(Clone, Copy, Debug)]
pub struct BruteHit {
    pub t: f64,
    pub point: DVec3,
    pub u: f64,
    pub v: f64,
    pub cos: f64,
}

/// Every hit of the ray on `patch` tessellated into `2 n^2` triangles, each tested (no
/// acceleration structure): an independent reference with an error of `O(1/n^2)`.
pub fn brute_hits(patch: &BezierPatch, ray: &renderer::math::Ray, n: usize) -> Vec<BruteHit> {
    use renderer::geometry::triangle::{Triangle, WatertightRay};
    let mut grid = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            grid.push(patch.eval(i as f64 / n as f64, j as f64 / n as f64));
        }
    }
    let wr = WatertightRay::new(ray.dir);
    let dn = ray.dir.normalize();
    let mut hits: Vec<BruteHit> = Vec::new();
    let h = 1.0 / n as f64;
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (
                grid[j * (n + 1) + i],
                grid[j * (n + 1) + i + 1],
                grid[(j + 1) * (n + 1) + i],
                grid[(j + 1) * (n + 1) + i + 1],
            );
            // Parameters of the corners, in the triangles' vertex order.
            let quads =
                [([a, b, d], [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)]), ([a, d, c], [(0.0, 0.0), (1.0, 1.0), (0.0, 1.0)])];
            for (v, uv) in quads {
                let tri = Triangle { v };
                if let Some(th) = tri.intersect(ray, &wr) {
                    let b0 = 1.0 - th.b1 - th.b2;
                    let pu = uv[0].0 * b0 + uv[1].0 * th.b1 + uv[2].0 * th.b2;
                    let pv = uv[0].1 * b0 + uv[1].1 * th.b1 + uv[2].1 * th.b2;
                    hits.push(BruteHit {
                        t: th.t,
                        point: ray.at(th.t),
                        u: (i as f64 + pu) * h,
                        v: (j as f64 + pv) * h,
                        cos: tri.geometric_normal().dot(dn),
                    });
                }
            }
        }
    }
    hits.sort_by(|a, b| a.t.total_cmp(&b.t));
    hits.dedup_by(|a, b| (a.point - b.point).length() < 1e-9);
    hits
}

/// One entity of a hand-written IGES file: type, form, parameters after the type (comma
/// separated, no terminator), 124 pointer, status digits (8 characters).
pub struct IgesEntity<'a> {
    pub etype: i32,
    pub form: i32,
    pub params: &'a str,
    pub transform: i64,
    pub status: &'a str,
}

impl<'a> IgesEntity<'a> {
    pub fn new(etype: i32, form: i32, params: &'a str) -> Self {
        Self { etype, form, params, transform: 0, status: "00000000" }
    }

    /// A subordinate (physically dependent) entity: not drawn on its own.
    pub fn sub(etype: i32, form: i32, params: &'a str) -> Self {
        Self { status: "00010000", ..Self::new(etype, form, params) }
    }
}

/// A valid IGES 5.3 file (units MM, delimiters `,` and `;`) of `entities`; entity `k` has the
/// directory pointer `2 k + 1`.
pub fn iges_file(entities: &[IgesEntity]) -> String {
    let rec = |letter: char, chunks: &[String]| -> Vec<String> {
        chunks.iter().enumerate().map(|(k, c)| format!("{c:<72}{letter}{:>7}", k + 1)).collect()
    };
    let (mut d, mut p) = (Vec::new(), Vec::<String>::new());
    for (k, e) in entities.iter().enumerate() {
        let text = format!("{},{};", e.etype, e.params);
        let chunks: Vec<String> = text.as_bytes().chunks(64).map(|c| String::from_utf8_lossy(c).into_owned()).collect();
        let (t, form, xf, st) = (e.etype, e.form, e.transform, e.status);
        d.push(format!("{t:>8}{:>8}{:>8}{:>8}{:>8}{:>8}{xf:>8}{:>8}{st:>8}", p.len() + 1, 0, 0, 0, 0, 0));
        d.push(format!("{t:>8}{:>8}{:>8}{:>8}{form:>8}{:>8}{:>8}{:>8}{:>8}", 0, 0, chunks.len(), "", "", "", 0));
        p.extend(chunks.into_iter().map(|c| format!("{c:<64}{:>8}", 2 * k + 1)));
    }
    let g = "1H,,1H;,4Htest,8Htest.igs,4Htest,4Htest,32,38,6,308,15,4Htest,1.,2,2HMM,1,1.,13H260101.000000,\
             1E-6,10.,1Hx,1Hy,11,0;";
    let gch: Vec<String> = g.as_bytes().chunks(72).map(|c| String::from_utf8_lossy(c).into_owned()).collect();
    let (s, g, d, p) = (rec('S', &["hand-written".into()]), rec('G', &gch), rec('D', &d), rec('P', &p));
    let t = rec('T', &[format!("S{:>7}G{:>7}D{:>7}P{:>7}", s.len(), g.len(), d.len(), p.len())]);
    [s, g, d, p, t].concat().join("\n") + "\n"
}
