//! The immutable, traceable form of a scene: patches split into sub-patches, triangles, and
//! one BVH over both. Two-phase queries as in pbrt: `intersect` finds the closest hit cheaply,
//! `surface` builds normal and material only for it.

use std::time::Instant;

use glam::{DVec2, DVec3, DVec4};
use rayon::prelude::*;

use crate::accel::bvh::{BuildPrim, Bvh, BvhSettings, RayBox};
use crate::accel::wide::Bvh4;
use crate::geometry::patch::Patch;
use crate::geometry::rational_patch::RationalPatch;
use crate::geometry::subpatch::{SubPatch, SubPatchBuild, Subdivision, split_patch};
use crate::geometry::triangle::{Triangle, WatertightRay};
use crate::intersect::{IntersectSettings, Keep, PatchHit, Query, RayPlanes, intersect_subpatch};
use crate::math::{Aabb, Ray};
use crate::memory::{Limit, MemoryError};
use crate::scene::Geometry;
use crate::stats::{self, Event};
use crate::trim::TrimState;
use crate::trim::prepared::{PreparedTrims, TrimBuildSettings};
use std::cell::OnceCell;

pub mod cache;

/// Everything that decides how geometry is prepared and intersected.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GeometrySettings {
    pub subdivision: Subdivision,
    pub intersect: IntersectSettings,
    pub bvh: BvhSettings,
}

impl GeometrySettings {
    /// Within what a build can take from another process: at most 2^12 x 2^12 fixed
    /// sub-patches per patch, 1 to 64 primitives per leaf, 2 to 256 bins.
    pub fn clamped(mut self) -> Self {
        if let Subdivision::Fixed { level } = &mut self.subdivision {
            *level = (*level).min(12);
        }
        self.bvh.max_leaf = self.bvh.max_leaf.clamp(1, 64);
        self.bvh.bins = self.bvh.bins.clamp(2, 256);
        self
    }
}

const TRIANGLE_BIT: u32 = 1 << 31;

/// Rays starting farther than this many diagonals from the scene's centre are restarted near
/// it (see [`TraceScene::intersect`]).
pub const FAR: f64 = 1e3;

/// A ray leaving a surface ([`TraceScene::leave`]) and the patch point it leaves from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Departure {
    pub ray: Ray,
    from: Option<Leaving>,
}

/// The patch point a ray leaves from, towards the side its origin was moved to.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Leaving {
    patch: u32,
    u: f64,
    v: f64,
}

/// What a hit landed on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HitKind {
    Patch { patch: u32, u: f64, v: f64, steps: u32, fallback: bool },
    Triangle { index: u32, b1: f64, b2: f64 },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f64,
    pub point: DVec3,
    pub kind: HitKind,
}

/// The shading frame at a hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Unit normal, from the exact patch derivatives (or the mesh's vertex normals).
    pub normal: DVec3,
    pub geometric_normal: DVec3,
    pub material: u32,
    /// Texture coordinates: a patch's own `(u, v)`, a triangle's interpolated vertex
    /// coordinates (its barycentrics `(b1, b2)` without them).
    pub uv: DVec2,
}

/// Counts and timings of the preprocess.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BuildStats {
    pub patches: usize,
    pub subpatches: usize,
    pub triangles: usize,
    pub nodes: usize,
    pub depth: usize,
    pub split_seconds: f64,
    pub bvh_seconds: f64,
    pub memory_bytes: usize,
}

/// Peak bytes of the build per sub-patch (the pieces, the build primitives, the binary and
/// the 4-wide BVH), measured: 10,000 teapots, 11.84 M pieces, 6.64 GB peak resident.
const BUILD_BYTES_PER_PIECE: f64 = 560.0;

/// Patches split to estimate a scene's pieces: all of them up to this many, else an even
/// sample of this many.
const ESTIMATE_SAMPLE: usize = 1024;

/// What building a scene would take, before it is built ([`TraceScene::estimate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuildEstimate {
    pub pieces: f64,
    /// Peak bytes beyond the scene itself.
    pub peak_bytes: u64,
}

/// What the build derives from a scene, beside the trims: what the build cache keeps.
struct Derived {
    patch_diag: Vec<f64>,
    subpatches: Vec<SubPatch>,
    /// [`restricted_nets`] of the sub-patches.
    nets: (Vec<RationalPatch>, Vec<u32>),
    bvh: Bvh4,
    bounds: Aabb,
    stats: BuildStats,
}

pub struct TraceScene {
    pub patches: Vec<Patch>,
    patch_diag: Vec<f64>,
    patch_material: Vec<u32>,
    pub subpatches: Vec<SubPatch>,
    /// The control nets of the sub-patches of rational patches above degree 3, restricted to
    /// their ranges once here rather than by every fallback entry (a degree-14 column's
    /// restriction costs thousands of instructions; below degree 4 it is cheap, on the stack):
    /// `nets[net_of[sub]]`, `net_of[sub] == u32::MAX` where there is none.
    nets: Vec<RationalPatch>,
    net_of: Vec<u32>,
    pub triangles: Vec<Triangle>,
    triangle_normals: Vec<Option<[DVec3; 3]>>,
    triangle_uvs: Vec<Option<[DVec2; 3]>>,
    triangle_material: Vec<u32>,
    pub bvh: Bvh4,
    pub bounds: Aabb,
    /// `bounds`' centre, squared extent and diagonal, for [`TraceScene::near`].
    far_test: (DVec3, f64, f64),
    pub settings: GeometrySettings,
    pub stats: BuildStats,
    /// The scene's trims: grids, per-patch maps, culling statistics and repair warnings.
    pub trims: PreparedTrims,
}

/// What the primitive tests need of a ray, made when the first primitive is tested: most
/// camera rays reach none, and the set-up (a square root and four divisions) cost such a ray
/// a third of its time.
struct RaySetup<'a> {
    ray: &'a Ray,
    planes: OnceCell<RayPlanes>,
    watertight: OnceCell<WatertightRay>,
}

impl<'a> RaySetup<'a> {
    fn new(ray: &'a Ray) -> Self {
        Self { ray, planes: OnceCell::new(), watertight: OnceCell::new() }
    }

    #[inline]
    fn planes(&self) -> &RayPlanes {
        self.planes.get_or_init(|| RayPlanes::new(self.ray))
    }

    #[inline]
    fn watertight(&self) -> &WatertightRay {
        self.watertight.get_or_init(|| WatertightRay::new(self.ray.dir))
    }
}

impl TraceScene {
    pub fn build(scene: &Geometry, settings: &GeometrySettings) -> TraceScene {
        Self::build_with_trims(scene, settings, &TrimBuildSettings::default())
    }

    /// The pieces and peak memory of building `scene`, from splitting an even sample of its
    /// patches (all of them up to [`ESTIMATE_SAMPLE`]); trims only remove pieces, so this is
    /// an upper bound for trimmed models.
    pub fn estimate(scene: &Geometry, settings: &GeometrySettings) -> BuildEstimate {
        let n = scene.patches.len();
        let stride = n.div_ceil(ESTIMATE_SAMPLE).max(1);
        let scene_size = scene.bounds().diagonal();
        // One patch from each run of `stride`, at a hashed place in the run: a regular stride
        // would see only one patch of a model placed many times.
        let (sampled, pieces) = (0..n.div_ceil(stride))
            .into_par_iter()
            .map(|k| {
                let i = (k * stride + crate::sampling::mix64(k as u64) as usize % stride).min(n - 1);
                let mut out = Vec::new();
                split_patch(0, &scene.patches[i].patch, settings.subdivision, scene_size, &mut out);
                (1usize, out.len())
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        let pieces = if sampled == 0 { 0.0 } else { pieces as f64 * n as f64 / sampled as f64 };
        let patch_bytes: usize = scene.patches.iter().map(|p| p.patch.memory_bytes()).sum();
        let triangle_bytes =
            scene.triangles.len() * (std::mem::size_of::<Triangle>() + 2 * std::mem::size_of::<BuildPrim>());
        let peak = patch_bytes as f64 + triangle_bytes as f64 + pieces * BUILD_BYTES_PER_PIECE;
        BuildEstimate { pieces, peak_bytes: peak as u64 }
    }

    /// [`TraceScene::build`], after checking its [`estimate`](TraceScene::estimate) against the
    /// memory limit ([`crate::memory`]): a scene too big for the machine is an error before
    /// anything large is allocated.
    pub fn try_build(scene: &Geometry, settings: &GeometrySettings) -> Result<TraceScene, MemoryError> {
        if let Some(limit) = Limit::current()? {
            let e = Self::estimate(scene, settings);
            limit.check(e.peak_bytes, || {
                format!(
                    "building {} patches and {} triangles for tracing (about {:.0} sub-patches)",
                    scene.patches.len(),
                    scene.triangles.len(),
                    e.pieces
                )
            })?;
        }
        Ok(Self::build(scene, settings))
    }

    /// As [`TraceScene::build`], with explicit trim preprocessing settings.
    pub fn build_with_trims(scene: &Geometry, settings: &GeometrySettings, trim: &TrimBuildSettings) -> TraceScene {
        let t0 = Instant::now();
        let patches: Vec<Patch> = scene.patches.iter().map(|p| p.patch.clone()).collect();
        let scene_size = scene.bounds().diagonal();
        let mut pieces: Vec<SubPatchBuild> = patches
            .par_iter()
            .enumerate()
            .fold(Vec::new, |mut out, (i, p)| {
                split_patch(i as u32, p, settings.subdivision, scene_size, &mut out);
                out
            })
            .flatten()
            .collect();
        // Each patch's size from its pieces' boxes (its Newton tolerance is relative to it).
        let mut patch_box = vec![Aabb::EMPTY; patches.len()];
        for b in &pieces {
            let k = b.sub.patch as usize;
            patch_box[k] = patch_box[k].union(b.bounds);
        }
        let patch_diag: Vec<f64> = patch_box.iter().map(|b| b.diagonal()).collect();
        // Trim preprocess: drop sub-patches wholly outside their trims, shrink the rest.
        let mut trims = PreparedTrims::build(&scene.trim_surfaces, &scene.patch_trims, patches.len(), trim);
        trims.prepare_subpatches(&patches, &mut pieces);
        let split_seconds = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let triangles: Vec<Triangle> = scene.triangles.iter().map(|t| t.tri).collect();
        let mut prims: Vec<BuildPrim> = pieces
            .par_iter()
            .enumerate()
            .map(|(i, s)| BuildPrim { bounds: s.bounds, centroid: s.bounds.center(), id: i as u32 })
            .collect();
        prims.par_extend(triangles.par_iter().enumerate().map(|(i, t)| {
            let b = t.bounds();
            BuildPrim { bounds: b, centroid: b.center(), id: i as u32 | TRIANGLE_BIT }
        }));
        // The surviving pieces' boxes: tighter than the patches' control nets (a rational
        // net's points can lie far from its surface, and trims cut pieces away).
        let bounds = prims.iter().fold(Aabb::EMPTY, |b, p| b.union(p.bounds));
        let bounds = if bounds.is_empty() { scene.bounds() } else { bounds };
        let binary = Bvh::build(prims, &settings.bvh);
        let bvh = Bvh4::from_binary(&binary);
        let bvh_seconds = t1.elapsed().as_secs_f64();
        let subpatches: Vec<SubPatch> = pieces.into_iter().map(|p| p.sub).collect();
        let nets = restricted_nets(&patches, &subpatches);
        let memory_bytes = patches.iter().map(|p| p.memory_bytes() + 12).sum::<usize>()
            + subpatches.len() * (std::mem::size_of::<SubPatch>() + 4)
            + nets.0.iter().map(net_bytes).sum::<usize>()
            + triangles.len() * (std::mem::size_of::<Triangle>() + 4)
            + bvh.memory_bytes();
        let stats = BuildStats {
            patches: patches.len(),
            subpatches: subpatches.len(),
            triangles: triangles.len(),
            nodes: bvh.nodes.len(),
            depth: binary.depth(),
            split_seconds,
            bvh_seconds,
            memory_bytes,
        };
        let derived = Derived { patch_diag, subpatches, nets, bvh, bounds, stats };
        Self::assemble(scene, settings, patches, triangles, derived, trims)
    }

    /// The traceable scene from `scene`'s own data (its `patches` and `triangles` as taken
    /// from it) and what the build derived from them.
    fn assemble(
        scene: &Geometry,
        settings: &GeometrySettings,
        patches: Vec<Patch>,
        triangles: Vec<Triangle>,
        derived: Derived,
        trims: PreparedTrims,
    ) -> TraceScene {
        let Derived { patch_diag, subpatches, nets: (nets, net_of), bvh, bounds, stats } = derived;
        TraceScene {
            nets,
            net_of,
            patch_material: scene.patches.iter().map(|p| p.material).collect(),
            patches,
            patch_diag,
            subpatches,
            triangle_normals: scene.triangles.iter().map(|t| t.normals).collect(),
            triangle_uvs: scene.triangles.iter().map(|t| t.uv).collect(),
            triangle_material: scene.triangles.iter().map(|t| t.material).collect(),
            triangles,
            far_test: (bounds.center(), bounds.extent().length_squared(), bounds.diagonal()),
            bounds,
            bvh,
            settings: *settings,
            stats,
            trims,
        }
    }

    /// The distance below which a hit counts as the ray's own origin: rays leaving a surface
    /// start at `t_min = self_epsilon() / |d|`.
    pub fn self_epsilon(&self) -> f64 {
        1e-9 * self.bounds.diagonal().max(f64::MIN_POSITIVE)
    }

    /// The ray leaving `hit` along `dir` on the side of the unit normal `side`, up to
    /// `t_max`: its origin is moved `4 self_epsilon` off the surface to that side (as pbrt's
    /// `OffsetRayOrigin`, with a scene-relative bound), since a ray starting on the surface
    /// itself stays within rounding of it for a while when `dir` is (nearly) tangent (about
    /// `sqrt(2 r eps) ~ 1e-8 r` on a sphere of radius `r`), and finds it again there.
    pub fn leave(&self, hit: &Hit, side: DVec3, dir: DVec3, t_max: f64) -> Departure {
        let eps = self.self_epsilon();
        let ray = Ray::new(hit.point + side * eps * 4.0, dir).with_range(eps, t_max);
        let from = match hit.kind {
            HitKind::Patch { patch, u, v, .. } if dir.dot(side) > 0.0 => Some(Leaving { patch, u, v }),
            _ => None,
        };
        Departure { ray, from }
    }

    /// Where a departing ray leaves sub-patch `sub` from, if it leaves from this piece: the
    /// intersector then skips what can only be that origin ([`intersect_subpatch`]).
    #[inline]
    fn leaving(sub: &SubPatch, from: Option<&Leaving>) -> Option<(f64, f64)> {
        from.filter(|l| {
            l.patch == sub.patch
                && (sub.u0 as f64..=sub.u1 as f64).contains(&l.u)
                && (sub.v0 as f64..=sub.v1 as f64).contains(&l.v)
        })
        .map(|l| (l.u, l.v))
    }

    /// Calls `f(prim_ref, t_max) -> new t_max or None (stop)` over the BVH's candidates.
    #[inline]
    fn candidates(&self, ray: &Ray, mut f: impl FnMut(u32, f64) -> Option<f64>) {
        let rb = RayBox::new(ray);
        let t_max = if ray.t_max.is_finite() { ray.t_max as f32 * (1.0 + 2.0 * f32::EPSILON) } else { f32::INFINITY };
        let mut tm = ray.t_max;
        self.bvh.traverse(&rb, t_max, |refs, _| {
            for &r in refs {
                tm = f(r, tm)?;
            }
            Some(if tm.is_finite() { tm as f32 * (1.0 + 2.0 * f32::EPSILON) } else { f32::INFINITY })
        });
    }

    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn test_prim(
        &self,
        r: u32,
        setup: &RaySetup,
        t_max: f64,
        query: Query,
        from: Option<&Leaving>,
        out: &mut impl FnMut(Hit),
        trimmed: &mut impl FnMut(Hit),
    ) {
        if r & TRIANGLE_BIT != 0 {
            let index = r & !TRIANGLE_BIT;
            stats::count(Event::Triangle);
            let ray = Ray { t_max, ..*setup.ray };
            if let Some(h) = self.triangles[index as usize].intersect(&ray, setup.watertight()) {
                let point = ray.at(h.t);
                out(Hit { t: h.t, point, kind: HitKind::Triangle { index, b1: h.b1, b2: h.b2 } });
            }
        } else {
            let sub = &self.subpatches[r as usize];
            let pi = sub.patch as usize;
            stats::count(Event::SubPatch);
            let leaving = Self::leaving(sub, from);
            let hit = |h: PatchHit| Hit {
                t: h.t,
                point: h.point,
                kind: HitKind::Patch { patch: sub.patch, u: h.u, v: h.v, steps: h.steps, fallback: h.fallback },
            };
            let (diag, s) = (self.patch_diag[pi], &self.settings.intersect);
            let (ray, rp) = (setup.ray, setup.planes());
            let range = (ray.t_min, t_max);
            let net = self.nets.get(self.net_of[r as usize] as usize);
            let run = |query: Query, keep: Keep, found: &mut dyn FnMut(PatchHit)| match &self.patches[pi] {
                Patch::Bicubic(p) => {
                    intersect_subpatch(p, diag, sub, None, rp, range, query, leaving, keep, s, &mut { found })
                }
                Patch::Rational(p) => {
                    intersect_subpatch(p, diag, sub, net, rp, range, query, leaving, keep, s, &mut { found })
                }
            };
            // On a trimmed patch the closest and any-hit queries stop only at kept roots (a
            // trimmed-away root may hide a kept farther one); listing every hit, the trim
            // sorts them.
            let Some(m) = self.trims.patch(pi) else { return run(query, None, &mut |h| out(hit(h))) };
            if query == Query::All {
                run(Query::All, None, &mut |h| {
                    if self.trims.keeps(m, h.u, h.v) { out(hit(h)) } else { trimmed(hit(h)) }
                });
            } else {
                run(query, Some(&|u, v| self.trims.keeps(m, u, v)), &mut |h| out(hit(h)));
            }
        }
    }

    /// A ray from farther than [`FAR`] diagonals restarts a diagonal before the scene
    /// ([`Ray::advanced`]); returns the ray to trace and the shift to add to its hits' `t`.
    fn near(&self, ray: &Ray) -> (Ray, f64) {
        // Squared lengths: most rays start near, and need no square root.
        let (c, diag2, diag) = self.far_test;
        let dd = ray.dir.length_squared();
        if !((ray.origin - c).length_squared() > FAR * FAR * diag2) || !(dd > 0.0) {
            return (*ray, 0.0);
        }
        let s = (c - ray.origin).dot(ray.dir) / dd - diag / dd.sqrt();
        if s > ray.t_min { (ray.advanced(s), s) } else { (*ray, 0.0) }
    }

    /// The closest hit in `(t_min, t_max)`.
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let (r, s) = self.near(ray);
        self.intersect_near(&r).map(|h| Hit { t: h.t + s, ..h })
    }

    /// Whether anything is hit in `(t_min, t_max)`: stops at the first hit.
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.occluded_near(&self.near(ray).0, None)
    }

    /// [`TraceScene::occluded`] for a ray leaving a surface: the same answer, without
    /// searching the piece it leaves where that piece cannot be crossed again.
    pub fn occluded_departing(&self, d: &Departure) -> bool {
        self.occluded_near(&self.near(&d.ray).0, d.from.as_ref())
    }

    /// Every hit along the ray in order of `t`; a point found on two sub-patches or patches
    /// (a shared edge or corner) is reported once.
    pub fn intersect_all(&self, ray: &Ray) -> Vec<Hit> {
        let (r, s) = self.near(ray);
        self.intersect_all_near(&r).into_iter().map(|h| Hit { t: h.t + s, ..h }).collect()
    }

    /// Every patch or triangle hit along the ray in order of `t`, including those the trims cut
    /// away, each with its trim state (for `freeform trace` and the trim statistics).
    pub fn intersect_all_classified(&self, ray: &Ray) -> Vec<(Hit, TrimState)> {
        let (r, s) = self.near(ray);
        self.intersect_all_classified_near(&r).into_iter().map(|(h, st)| (Hit { t: h.t + s, ..h }, st)).collect()
    }

    /// What the trim makes of a hit.
    pub fn trim_state(&self, hit: &Hit) -> TrimState {
        match hit.kind {
            HitKind::Patch { patch, u, v, .. } => self.trims.state(patch as usize, u, v),
            HitKind::Triangle { .. } => TrimState::Untrimmed,
        }
    }

    fn intersect_all_classified_near(&self, ray: &Ray) -> Vec<(Hit, TrimState)> {
        let setup = RaySetup::new(ray);
        let mut hits: Vec<(Hit, TrimState)> = Vec::new();
        let hits_cell = std::cell::RefCell::new(&mut hits);
        self.candidates(ray, |r, t_max| {
            self.test_prim(
                r,
                &setup,
                t_max,
                Query::All,
                None,
                &mut |h| {
                    let s = self.trim_state(&h);
                    hits_cell.borrow_mut().push((h, s))
                },
                &mut |h| hits_cell.borrow_mut().push((h, TrimState::Trimmed)),
            );
            Some(t_max)
        });
        hits.sort_by(|a, b| a.0.t.total_cmp(&b.0.t));
        let eps = 1e-7 * self.bounds.diagonal();
        hits.dedup_by(|b, a| a.1 == b.1 && (a.0.point - b.0.point).length() <= eps);
        hits
    }

    fn intersect_near(&self, ray: &Ray) -> Option<Hit> {
        let setup = RaySetup::new(ray);
        let mut best: Option<Hit> = None;
        self.candidates(ray, |r, t_max| {
            let mut tm = t_max;
            self.test_prim(
                r,
                &setup,
                t_max,
                Query::Closest,
                None,
                &mut |h| {
                    if h.t < tm {
                        tm = h.t;
                        best = Some(h);
                    }
                },
                &mut |_| {},
            );
            Some(tm)
        });
        best
    }

    fn occluded_near(&self, ray: &Ray, from: Option<&Leaving>) -> bool {
        let setup = RaySetup::new(ray);
        let mut hit = false;
        self.candidates(ray, |r, t_max| {
            self.test_prim(r, &setup, t_max, Query::Any, from, &mut |_| hit = true, &mut |_| {});
            if hit { None } else { Some(t_max) }
        });
        hit
    }

    fn intersect_all_near(&self, ray: &Ray) -> Vec<Hit> {
        let setup = RaySetup::new(ray);
        let mut hits = Vec::new();
        self.candidates(ray, |r, t_max| {
            self.test_prim(r, &setup, t_max, Query::All, None, &mut |h| hits.push(h), &mut |_| {});
            Some(t_max)
        });
        hits.sort_by(|a, b| a.t.total_cmp(&b.t));
        let eps = 1e-7 * self.bounds.diagonal();
        hits.dedup_by(|b, a| (a.point - b.point).length() <= eps);
        hits
    }

    /// Triangle `index`'s texture coordinates at its corners, if its mesh gave any.
    pub fn triangle_uv(&self, index: usize) -> Option<[DVec2; 3]> {
        self.triangle_uvs.get(index).copied().flatten()
    }

    /// Normal and material at a hit.
    pub fn surface(&self, hit: &Hit) -> Surface {
        match hit.kind {
            HitKind::Patch { patch, u, v, .. } => {
                let n = self.patches[patch as usize].normal(u, v).unwrap_or(DVec3::Z);
                let material = self.patch_material[patch as usize];
                Surface { normal: n, geometric_normal: n, material, uv: DVec2::new(u, v) }
            }
            HitKind::Triangle { index, b1, b2 } => {
                let i = index as usize;
                let g = self.triangles[i].geometric_normal();
                let n = match self.triangle_normals[i] {
                    Some(vn) => (vn[0] * (1.0 - b1 - b2) + vn[1] * b1 + vn[2] * b2).normalize_or(g),
                    None => g,
                };
                let uv = match self.triangle_uvs[i] {
                    Some(t) => t[0] * (1.0 - b1 - b2) + t[1] * b1 + t[2] * b2,
                    None => DVec2::new(b1, b2),
                };
                Surface { normal: n, geometric_normal: g, material: self.triangle_material[i], uv }
            }
        }
    }
}

/// Memory the restricted nets may take: a car body's 2 x 14 fillets need 8 MB; a scene of
/// 75 impellers, whose 5 x 5 pieces would take some 170 MB, keeps to this.
const NET_BUDGET: usize = 64 << 20;

/// The restricted nets of the sub-patches of rational patches above degree 3
/// ([`TraceScene`]'s `nets`), in order up to [`NET_BUDGET`], and each sub-patch's index into
/// them.
pub(crate) fn restricted_nets(patches: &[Patch], subpatches: &[SubPatch]) -> (Vec<RationalPatch>, Vec<u32>) {
    let mut left = NET_BUDGET;
    let mut picked = Vec::new();
    let net_of = subpatches
        .iter()
        .map(|s| match &patches[s.patch as usize] {
            Patch::Rational(p) if p.deg[0].max(p.deg[1]) > 3 && left >= net_bytes(p) => {
                left -= net_bytes(p);
                picked.push((s, p));
                picked.len() as u32 - 1
            }
            _ => u32::MAX,
        })
        .collect();
    let nets = picked.par_iter().map(|(s, p)| p.restrict(s.u0 as f64, s.u1 as f64, s.v0 as f64, s.v1 as f64)).collect();
    (nets, net_of)
}

fn net_bytes(p: &RationalPatch) -> usize {
    p.cp.len() * std::mem::size_of::<DVec4>() + std::mem::size_of::<RationalPatch>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::ScenePatch;

    #[test]
    fn sub_patches_with_restricted_nets_trace_as_without() {
        // A wavy rational 6 x 4 patch with uneven weights: many sub-patches, each with a net.
        let cp = (0..35)
            .map(|k| {
                let (i, j) = ((k % 7) as f64 / 6.0, (k / 7) as f64 / 4.0);
                let w = 1.0 + 0.6 * (i * 5.0 + j * 3.0).sin().abs();
                (DVec3::new(i, j, 0.4 * (i * 9.0).sin() * (j * 5.0).cos()) * w).extend(w)
            })
            .collect();
        let patch = RationalPatch::new([6, 4], cp).expect("valid");
        let g =
            Geometry { patches: vec![ScenePatch { patch: Patch::Rational(patch), material: 0 }], ..Default::default() };
        let with = TraceScene::build(&g, &GeometrySettings::default());
        assert!(with.subpatches.len() > 8 && with.nets.len() == with.subpatches.len());
        let mut without = TraceScene::build(&g, &GeometrySettings::default());
        without.net_of.iter_mut().for_each(|n| *n = u32::MAX);
        let mut hits = 0;
        stats::start();
        for k in 0..4000 {
            let (x, y) = ((k % 63) as f64 / 60.0, (k / 63) as f64 / 60.0);
            // Steep rays, and level ones through the waves, which cross them again and again
            // (the fallback's work).
            let ray = if k % 2 == 0 {
                Ray::new(DVec3::new(x, y, 1.0), DVec3::new(0.1, 0.2, -1.0))
            } else {
                Ray::new(DVec3::new(-0.1, y, 0.6 * x - 0.3), DVec3::new(1.0, 0.1, 0.01))
            };
            let (a, b) = (with.intersect(&ray), without.intersect(&ray));
            assert_eq!(a, b, "ray {k}");
            assert_eq!(with.intersect_all(&ray), without.intersect_all(&ray), "ray {k}");
            hits += usize::from(a.is_some());
        }
        let counts = stats::finish();
        assert!(hits > 1000, "{hits} hits");
        assert!(counts[Event::Fallback as usize] > 100, "{counts:?}: the nets must be used");
    }
}
