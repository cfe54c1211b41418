//! The trims of a whole scene, prepared for tracing: one [`TrimGrid`] per surface, a flat
//! per-patch affine map into its surface's `(s, t)` domain, and the preprocess that drops
//! sub-patches lying wholly outside their trims and shrinks the bounds of the rest to their
//! kept part (paper, section 2.2: "consider the trimming curves when computing the bounding
//! box of the sub-patch").

use std::time::Instant;

use glam::DVec2;
use rayon::prelude::*;

use crate::geometry::patch::Patch;
use crate::geometry::subpatch::SubPatchBuild;
use crate::math::Aabb;
use crate::trim::grid::{RectState, TrimGrid, TrimGridSettings};
use crate::trim::{PatchTrim, TrimState, TrimSurface};

/// How trims are prepared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrimBuildSettings {
    pub grid: TrimGridSettings,
    /// Drop sub-patches wholly outside their trims before the BVH build.
    pub cull: bool,
    /// Quadtree levels used to shrink a partly trimmed sub-patch's bounds (0: no shrinking).
    pub shrink_depth: u32,
}

impl Default for TrimBuildSettings {
    fn default() -> Self {
        Self { grid: TrimGridSettings::default(), cull: true, shrink_depth: 3 }
    }
}

/// A patch's map into its surface's domain; `grid == u32::MAX` for an untrimmed patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchMap {
    pub grid: u32,
    pub s0: f64,
    pub ds: f64,
    pub t0: f64,
    pub dt: f64,
    /// `s`, `t` is an arc's angle ([`crate::trim::PatchTrim::angular`]).
    pub angular: [bool; 2],
}

const UNTRIMMED: PatchMap = PatchMap { grid: u32::MAX, s0: 0.0, ds: 1.0, t0: 0.0, dt: 1.0, angular: [false; 2] };

impl PatchMap {
    #[inline(always)]
    pub fn st(&self, u: f64, v: f64) -> DVec2 {
        let s = if self.angular[0] { crate::trim::arc_angle(self.s0, self.ds, u) } else { self.s0 + u * self.ds };
        let t = if self.angular[1] { crate::trim::arc_angle(self.t0, self.dt, v) } else { self.t0 + v * self.dt };
        DVec2::new(s, t)
    }

    /// The `(s, t)` box of the `(u, v)` box.
    fn st_rect(&self, u: (f64, f64), v: (f64, f64)) -> (DVec2, DVec2) {
        let (a, b) = (self.st(u.0, v.0), self.st(u.1, v.1));
        (a.min(b), a.max(b))
    }
}

/// Counts of the trim preprocess.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrimStats {
    pub surfaces: usize,
    pub trimmed_patches: usize,
    pub loops: usize,
    pub segments: usize,
    pub pieces: usize,
    /// Trimmed patches none of whose sub-patches survived.
    pub culled_patches: usize,
    /// Sub-patches of trimmed patches before culling.
    pub trimmed_subpatches: usize,
    pub culled_subpatches: usize,
    /// Sub-patches whose bounds shrank to their kept part.
    pub shrunk_subpatches: usize,
    /// Total surface area of the surviving trimmed sub-patches' boxes, before and after
    /// shrinking.
    pub box_area_before: f64,
    pub box_area_after: f64,
    pub build_seconds: f64,
    pub memory_bytes: usize,
}

#[derive(Clone, Debug, Default)]
pub struct PreparedTrims {
    pub grids: Vec<TrimGrid>,
    maps: Vec<PatchMap>,
    pub stats: TrimStats,
    pub settings: Option<TrimBuildSettings>,
    /// Repair warnings, each naming its surface.
    pub warnings: Vec<String>,
}

fn area(b: &Aabb) -> f64 {
    if b.is_empty() {
        return 0.0;
    }
    let d = b.max - b.min;
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

impl PreparedTrims {
    /// Grids for `surfaces` and maps for `patch_count` patches. Entries naming a missing patch
    /// or surface are skipped (the scene's validation reports them).
    pub fn build(
        surfaces: &[TrimSurface],
        patch_trims: &[PatchTrim],
        patch_count: usize,
        s: &TrimBuildSettings,
    ) -> Self {
        if patch_trims.is_empty() {
            return Self::default();
        }
        let t0 = Instant::now();
        let grids: Vec<TrimGrid> = surfaces.par_iter().map(|t| TrimGrid::build(t, &s.grid)).collect();
        let mut maps = vec![UNTRIMMED; patch_count];
        let mut trimmed = 0;
        for pt in patch_trims {
            let (p, g) = (pt.patch as usize, pt.surface as usize);
            if p < patch_count && g < grids.len() {
                trimmed += (maps[p].grid == u32::MAX) as usize;
                let (ds, dt) = (pt.s[1] - pt.s[0], pt.t[1] - pt.t[0]);
                maps[p] = PatchMap { grid: g as u32, s0: pt.s[0], ds, t0: pt.t[0], dt, angular: pt.angular };
            }
        }
        let mut warnings = Vec::new();
        for (k, g) in grids.iter().enumerate() {
            warnings.extend(g.warnings.iter().map(|w| format!("trim surface {k}: {w}")));
        }
        let stats = TrimStats {
            surfaces: grids.len(),
            trimmed_patches: trimmed,
            loops: grids.iter().map(|g| g.loops).sum(),
            segments: grids.iter().map(|g| g.segments).sum(),
            pieces: grids.iter().map(|g| g.pieces.len()).sum(),
            memory_bytes: grids.iter().map(|g| g.memory_bytes()).sum::<usize>()
                + maps.len() * std::mem::size_of::<PatchMap>(),
            build_seconds: t0.elapsed().as_secs_f64(),
            ..Default::default()
        };
        Self { grids, maps, stats, settings: Some(*s), warnings }
    }

    pub fn is_empty(&self) -> bool {
        self.grids.is_empty()
    }

    /// Patch `patch`'s map, if it is trimmed.
    #[inline(always)]
    pub fn patch(&self, patch: usize) -> Option<&PatchMap> {
        self.maps.get(patch).filter(|m| m.grid != u32::MAX)
    }

    /// Whether the hit at `(u, v)` of a patch with map `m` is kept.
    #[inline(always)]
    pub fn keeps(&self, m: &PatchMap, u: f64, v: f64) -> bool {
        crate::stats::count(crate::stats::Event::TrimLookup);
        self.grids[m.grid as usize].contains(m.st(u, v))
    }

    pub fn state(&self, patch: usize, u: f64, v: f64) -> TrimState {
        match self.patch(patch) {
            None => TrimState::Untrimmed,
            Some(m) if self.keeps(m, u, v) => TrimState::Kept,
            Some(_) => TrimState::Trimmed,
        }
    }

    /// Drops the sub-patches wholly outside their trims and shrinks the others' bounds.
    pub fn prepare_subpatches(&mut self, patches: &[Patch], pieces: &mut Vec<SubPatchBuild>) {
        let Some(s) = self.settings else { return };
        let t0 = Instant::now();
        let results: Vec<Option<(Aabb, Aabb)>> = pieces
            .par_iter()
            .map(|b| {
                let pi = b.sub.patch as usize;
                let m = self.patch(pi)?;
                let g = &self.grids[m.grid as usize];
                let u = (b.sub.u0 as f64, b.sub.u1 as f64);
                let v = (b.sub.v0 as f64, b.sub.v1 as f64);
                let kept = if s.cull || s.shrink_depth > 0 {
                    kept_bounds(&patches[pi], g, m, u, v, s.shrink_depth, &b.bounds)
                } else {
                    b.bounds
                };
                Some((b.bounds, kept))
            })
            .collect();
        let mut st = self.stats;
        let mut alive = vec![false; patches.len()];
        let mut trimmed_seen = vec![false; patches.len()];
        let mut out = Vec::with_capacity(pieces.len());
        for (mut b, r) in pieces.drain(..).zip(results) {
            match r {
                None => out.push(b),
                Some((before, kept)) => {
                    let pi = b.sub.patch as usize;
                    trimmed_seen[pi] = true;
                    st.trimmed_subpatches += 1;
                    if kept.is_empty() && s.cull {
                        st.culled_subpatches += 1;
                        continue;
                    }
                    alive[pi] = true;
                    let kept = if kept.is_empty() { before } else { kept };
                    st.box_area_before += area(&before);
                    st.box_area_after += area(&kept);
                    if kept != before {
                        st.shrunk_subpatches += 1;
                    }
                    b.bounds = kept;
                    out.push(b);
                }
            }
        }
        st.culled_patches = (0..patches.len()).filter(|&p| trimmed_seen[p] && !alive[p]).count();
        st.build_seconds += t0.elapsed().as_secs_f64();
        self.stats = st;
        *pieces = out;
    }
}

/// The bounds of the part of `p` over `u x v` that the trim keeps (empty if none): a quadtree
/// over the piece, `depth` levels deep, dropping quadrants wholly outside the trim.
fn kept_bounds(p: &Patch, g: &TrimGrid, m: &PatchMap, u: (f64, f64), v: (f64, f64), depth: u32, whole: &Aabb) -> Aabb {
    let (lo, hi) = m.st_rect(u, v);
    match g.rect_state(lo, hi) {
        RectState::Outside => Aabb::EMPTY,
        RectState::Inside => *whole,
        RectState::Mixed if depth == 0 => *whole,
        RectState::Mixed => {
            let (um, vm) = (0.5 * (u.0 + u.1), 0.5 * (v.0 + v.1));
            let mut b = Aabb::EMPTY;
            for (uu, vv) in
                [((u.0, um), (v.0, vm)), ((um, u.1), (v.0, vm)), ((u.0, um), (vm, v.1)), ((um, u.1), (vm, v.1))]
            {
                let q = p.restrict(uu.0, uu.1, vv.0, vv.1).bounds();
                b = b.union(kept_bounds(p, g, m, uu, vv, depth - 1, &q));
            }
            // Never larger than the whole piece's box.
            if b.is_empty() { b } else { Aabb { min: b.min.max(whole.min), max: b.max.min(whole.max) } }
        }
    }
}
