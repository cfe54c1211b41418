//! Sub-patches: rectangles of a patch's parameter domain, each with tight bounds and a cone
//! bounding its normals, made by flatness-driven or fixed-level subdivision.

use glam::{DVec3, Vec3};

use crate::geometry::bezier_patch::BezierPatch;
use crate::geometry::patch::{BezierSurface, Patch};
use crate::geometry::rational_patch::restrict_grid;
use crate::math::Aabb;

/// How patches are split into sub-patches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Subdivision {
    /// Split until the control net deviates from its corner quad by at most
    /// `tolerance` times the patch's bounding diagonal and the normal cone is no wider
    /// than `max_cone_degrees` (or `max_depth` is reached).
    Flatness { tolerance: f64, max_cone_degrees: f64, max_depth: u32 },
    /// Split every patch into `2^level x 2^level` sub-patches.
    Fixed { level: u32 },
}

impl Default for Subdivision {
    fn default() -> Self {
        Subdivision::Flatness { tolerance: 0.02, max_cone_degrees: 40.0, max_depth: 6 }
    }
}

/// A piece `[u0, u1] x [v0, v1]` of patch `patch`. Dyadic ranges are exact in `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubPatch {
    pub patch: u32,
    pub u0: f32,
    pub u1: f32,
    pub v0: f32,
    pub v1: f32,
    /// Axis of a cone containing every normal of the piece.
    pub cone_axis: Vec3,
    /// Sine of the cone's half-angle; 1 or more when the cone is not bounded (the piece may
    /// fold towards any direction).
    pub cone_sin: f32,
    /// The piece's corners `S(u0, v0), S(u1, v0), S(u1, v1), S(u0, v1)`, in order around it.
    pub corners: [Vec3; 4],
    /// The piece lies within this distance of its corners' convex hull (its control points'
    /// deviation from their bilinear patch, [`crate::geometry::patch::net_flatness`]),
    /// rounding of the corners included.
    pub slack: f32,
}

impl SubPatch {
    /// Whether a ray along unit `dir` can cross this piece more than once (or touch it
    /// tangentially): true when some normal in the cone is perpendicular to `dir`.
    #[inline]
    pub fn may_fold_for(&self, dir: Vec3) -> bool {
        self.cone_axis.dot(dir).abs() <= self.cone_sin
    }
}

const C2: [f64; 3] = [1.0, 2.0, 1.0];
const C3: [f64; 4] = [1.0, 3.0, 3.0, 1.0];
const C5: [f64; 6] = [1.0, 5.0, 10.0, 10.0, 5.0, 1.0];

/// The Bézier coefficients of `Su x Sv`, a patch of degree (5, 5): each is a positive
/// combination of products of the hodographs' control vectors (Sederberg & Meyers 1988).
pub fn normal_coefficients(p: &BezierPatch) -> [DVec3; 36] {
    let mut du = [DVec3::ZERO; 12]; // 3 x 4: du[4 * i + j], i along u
    let mut dv = [DVec3::ZERO; 12]; // 4 x 3: dv[3 * i + j], j along v
    for j in 0..4 {
        for i in 0..3 {
            du[4 * i + j] = p.cp[4 * j + i + 1] - p.cp[4 * j + i];
        }
    }
    for j in 0..3 {
        for i in 0..4 {
            dv[3 * i + j] = p.cp[4 * (j + 1) + i] - p.cp[4 * j + i];
        }
    }
    let mut n = [DVec3::ZERO; 36];
    for i in 0..3 {
        for k in 0..4 {
            let wu = C2[i] * C3[k] / C5[i + k];
            for j in 0..4 {
                for l in 0..3 {
                    let w = wu * C3[j] * C2[l] / C5[j + l];
                    n[6 * (j + l) + i + k] += du[4 * i + j].cross(dv[3 * k + l]) * w;
                }
            }
        }
    }
    n
}

/// Whether the piece `q`, given in ray space (the two ray-plane distances and the ray
/// parameter), is a graph over the ray's plane: the Jacobian `x_u y_v - x_v y_u` of its
/// projection, a Bézier polynomial of degree (5, 5), has coefficients of one sign, so the
/// ray crosses it at most once. Zero coefficients come from collapsed edges (identical
/// control points), where the Jacobian vanishes only on the boundary.
pub fn single_valued_in_ray_space(q: &BezierPatch) -> bool {
    let mut du = [(0.0f64, 0.0f64); 12]; // 3 x 4: du[4 * i + j]
    let mut dv = [(0.0f64, 0.0f64); 12]; // 4 x 3: dv[3 * i + j]
    for j in 0..4 {
        for i in 0..3 {
            let d = q.cp[4 * j + i + 1] - q.cp[4 * j + i];
            du[4 * i + j] = (d.x, d.y);
        }
    }
    for j in 0..3 {
        for i in 0..4 {
            let d = q.cp[4 * (j + 1) + i] - q.cp[4 * j + i];
            dv[3 * i + j] = (d.x, d.y);
        }
    }
    let mut n = [0.0f64; 36];
    for i in 0..3 {
        for k in 0..4 {
            let wu = C2[i] * C3[k] / C5[i + k];
            for j in 0..4 {
                let a = du[4 * i + j];
                for l in 0..3 {
                    let b = dv[3 * k + l];
                    n[6 * (j + l) + i + k] += (a.0 * b.1 - a.1 * b.0) * (wu * C3[j] * C2[l] / C5[j + l]);
                }
            }
        }
    }
    one_sign(n)
}

/// Whether the coefficients of a Bézier polynomial have one sign, not all zero: then the
/// polynomial has that sign wherever it is nonzero.
pub fn one_sign(coefficients: impl IntoIterator<Item = f64>) -> bool {
    let (lo, hi) =
        coefficients.into_iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| (lo.min(c), hi.max(c)));
    (lo >= 0.0 && hi > 0.0) || (hi <= 0.0 && lo < 0.0)
}

/// A cone bounding the normals `Su x Sv` of `p`: every normal lies in the cone spanned by
/// the nonzero [`normal_coefficients`].
pub fn normal_cone(p: &BezierPatch) -> (DVec3, f64) {
    cone_of(&normal_coefficients(p))
}

/// The Bézier coefficients `c` (of degree `deg`) of a positive multiple of a patch's `Su x Sv`:
/// restricted to a sub-rectangle they bound that piece's normals, so a patch's are computed
/// once for all its sub-patches.
#[derive(Clone, Debug)]
pub struct NormalGrid {
    pub c: Vec<DVec3>,
    pub deg: [usize; 2],
}

impl NormalGrid {
    /// The coefficients of the piece over `u x v`.
    pub fn restrict(&self, u: (f64, f64), v: (f64, f64)) -> NormalGrid {
        let mut c = self.c.clone();
        restrict_grid(&mut c, self.deg, u.0, u.1, v.0, v.1);
        NormalGrid { c, deg: self.deg }
    }

    pub fn cone(&self) -> (DVec3, f64) {
        cone_of(&self.c)
    }

    /// Whether `Su x Sv` vanishes everywhere: the patch has no area (its control points
    /// coincide, or lie on one line).
    pub fn has_no_area(&self) -> bool {
        self.c.iter().all(|n| *n == DVec3::ZERO)
    }
}

/// The cone around the mean direction of `n` containing all of them (zero vectors, from
/// collapsed edges, excepted); half-angle sine 1 when they span more than a half-space.
pub fn cone_of(n: &[DVec3]) -> (DVec3, f64) {
    let scale = n.iter().map(|v| v.length()).fold(0.0, f64::max);
    if scale == 0.0 || !scale.is_finite() {
        return (DVec3::Z, 1.0);
    }
    let axis = n.iter().filter(|v| v.length() > 1e-12 * scale).map(|v| v.normalize()).sum::<DVec3>();
    if axis.length() < 1e-9 {
        return (DVec3::Z, 1.0);
    }
    let axis = axis.normalize();
    let mut min_cos: f64 = 1.0;
    for v in n {
        let l = v.length();
        if l > 1e-12 * scale {
            min_cos = min_cos.min(axis.dot(*v) / l);
        }
    }
    if min_cos <= 0.0 {
        return (axis, 1.0);
    }
    (axis, (1.0 - min_cos * min_cos).max(0.0).sqrt())
}

/// A sub-patch together with its control points and bounds (build-time only).
#[derive(Clone, Debug)]
pub struct SubPatchBuild {
    pub sub: SubPatch,
    pub bounds: Aabb,
}

/// The sub-patch `piece`, the part over `u x v` of patch `patch_id`, with its normal cone.
fn make<S: BezierSurface>(patch_id: u32, piece: &S, cone: (DVec3, f64), u: (f64, f64), v: (f64, f64)) -> SubPatchBuild {
    let (axis, sin) = cone;
    // Grow the cone slightly so rounding to f32 never makes it too narrow.
    let sin = if sin >= 1.0 { 2.0 } else { (sin + 1e-4).min(1.0) };
    let corners = piece.corners();
    let magnitude = corners.iter().map(|c| c.abs().max_element()).fold(0.0, f64::max);
    let slack = piece.flatness() * (1.0 + 1e-6) + magnitude * 4.0 * f32::EPSILON as f64;
    SubPatchBuild {
        sub: SubPatch {
            patch: patch_id,
            u0: u.0 as f32,
            u1: u.1 as f32,
            v0: v.0 as f32,
            v1: v.1 as f32,
            cone_axis: axis.as_vec3(),
            cone_sin: sin as f32,
            corners: corners.map(|c| c.as_vec3()),
            slack: (slack as f32).next_up(),
        },
        bounds: piece.bounds(),
    }
}

/// Rational pieces' normal cones are this fraction of a bicubic's (see [`split_patch`]).
const RATIONAL_CONE: f64 = 0.5;
/// Rational pieces of degree 3 or more lie within this fraction of the scene's size of their
/// corners' hull (see [`split_patch`]).
const HIGH_DEGREE_FLATNESS: f64 = 2e-3;

/// Splits one patch into sub-patches; `scene_size` is the scene's bounding diagonal.
///
/// A rational piece that may fold, or that a ray passes near but misses (its slack is large),
/// sends rays to the subdivision fallback, far dearer on a rational net than Newton. So
/// rational pieces get normal cones half as wide as a bicubic's (two more levels to reach
/// them), and those of degree 3 or more (whose control nets bound them loosely) also a
/// flatness of at most [`HIGH_DEGREE_FLATNESS`] of the scene. OCC models, camera rays on one
/// thread, instructions against the paper's bicubics at 1e-6 (was, with quarter cones and no
/// cap) and renderer memory: knob 1.01x (1.06x) in 0.31 MB (0.41), bottle 0.96x (0.97x) in
/// 0.40 MB (1.16), bracket 0.97x (0.99x) in 0.65 MB (1.74); car body 238 -> 181 M
/// instructions for 2 x 19,200 rays, in 2.12 MB (3.90).
pub fn split_patch(patch_id: u32, p: &Patch, mode: Subdivision, scene_size: f64, out: &mut Vec<SubPatchBuild>) {
    match p {
        Patch::Bicubic(b) => split(patch_id, b, mode, f64::INFINITY, out),
        Patch::Rational(r) => {
            let (mode, cap) = match mode {
                Subdivision::Flatness { tolerance, max_cone_degrees, max_depth } => {
                    let high = r.deg[0].max(r.deg[1]) >= 3;
                    let mode = Subdivision::Flatness {
                        tolerance,
                        max_cone_degrees: max_cone_degrees * RATIONAL_CONE,
                        max_depth: max_depth + 2,
                    };
                    (mode, if high { HIGH_DEGREE_FLATNESS * scene_size } else { f64::INFINITY })
                }
                fixed => (fixed, f64::INFINITY),
            };
            split(patch_id, r, mode, cap, out)
        }
    }
}

/// Splits `p` as `mode` says, its pieces within `cap` of their corners' hull too.
fn split<S: BezierSurface>(patch_id: u32, p: &S, mode: Subdivision, cap: f64, out: &mut Vec<SubPatchBuild>) {
    let normals = p.normal_grid();
    if normals.has_no_area() {
        return; // no ray meets it (a patch collapsed onto a point or a line)
    }
    match mode {
        Subdivision::Fixed { level } => {
            let n = 1u32 << level.min(10);
            for j in 0..n {
                for i in 0..n {
                    let u = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
                    let v = (j as f64 / n as f64, (j + 1) as f64 / n as f64);
                    let cone = normals.restrict(u, v).cone();
                    out.push(make(patch_id, &p.restrict(u.0, u.1, v.0, v.1), cone, u, v));
                }
            }
        }
        Subdivision::Flatness { tolerance, max_cone_degrees, max_depth } => {
            let diag = p.bounds().diagonal().max(f64::MIN_POSITIVE);
            let max_sin = max_cone_degrees.to_radians().sin();
            let whole = p.restrict(0.0, 1.0, 0.0, 1.0);
            let tol = (tolerance * diag).min(cap);
            split_flat(patch_id, whole, normals, (0.0, 1.0), (0.0, 1.0), tol, max_sin, max_depth, out);
        }
    }
}

/// Halves `piece` (the part over `u x v`, with its normal coefficients) across its longer
/// direction until it is flat and its normal cone narrow, or `depth` runs out.
#[allow(clippy::too_many_arguments)]
fn split_flat<S: BezierSurface>(
    id: u32,
    piece: S,
    normals: NormalGrid,
    u: (f64, f64),
    v: (f64, f64),
    tol: f64,
    max_sin: f64,
    depth: u32,
    out: &mut Vec<SubPatchBuild>,
) {
    let flat = piece.flatness() <= tol;
    if depth == 0 || flat {
        let cone = normals.cone();
        if depth == 0 || cone.1 <= max_sin {
            out.push(make(id, &piece, cone, u, v));
            return;
        }
    }
    let halves_u = || (normals.restrict((0.0, 0.5), (0.0, 1.0)), normals.restrict((0.5, 1.0), (0.0, 1.0)));
    let halves_v = || (normals.restrict((0.0, 1.0), (0.0, 0.5)), normals.restrict((0.0, 1.0), (0.5, 1.0)));
    // Too curved: across the longer direction. Flat but with too wide a normal cone: across
    // the direction the normals turn along (a cylinder's pieces are cut around it, never
    // along its axis, where cuts would narrow no cone).
    let (len_u, len_v) = edge_lengths(&piece.corners());
    let (along_u, (na, nb)) = if flat {
        let (hu, hv) = (halves_u(), halves_v());
        let wider = |h: &(NormalGrid, NormalGrid)| h.0.cone().1.max(h.1.cone().1);
        let (wu, wv) = (wider(&hu), wider(&hv));
        if wu < wv || (wu == wv && len_u >= len_v) { (true, hu) } else { (false, hv) }
    } else if len_u >= len_v {
        (true, halves_u())
    } else {
        (false, halves_v())
    };
    let (a, b) = if along_u { piece.split_u(0.5) } else { piece.split_v(0.5) };
    let (ra, rb) = if along_u {
        let m = 0.5 * (u.0 + u.1);
        (((u.0, m), v), ((m, u.1), v))
    } else {
        let m = 0.5 * (v.0 + v.1);
        ((u, (v.0, m)), (u, (m, v.1)))
    };
    split_flat(id, a, na, ra.0, ra.1, tol, max_sin, depth - 1, out);
    split_flat(id, b, nb, rb.0, rb.1, tol, max_sin, depth - 1, out);
}

/// The summed lengths of the two `u` edges and of the two `v` edges between `corners` (in
/// order around the piece).
pub fn edge_lengths(c: &[DVec3; 4]) -> (f64, f64) {
    ((c[1] - c[0]).length() + (c[2] - c[3]).length(), (c[3] - c[0]).length() + (c[2] - c[1]).length())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_patch_without_area_has_no_sub_patches() {
        let mut out = Vec::new();
        let point = Patch::Bicubic(BezierPatch::new([DVec3::new(1.0, 2.0, 3.0); 16]));
        let line = Patch::Bicubic(BezierPatch::new(std::array::from_fn(|k| DVec3::X * (k % 4) as f64)));
        for p in [&point, &line] {
            split_patch(0, p, Subdivision::default(), 1.0, &mut out);
            split_patch(0, p, Subdivision::Fixed { level: 2 }, 1.0, &mut out);
        }
        assert!(out.is_empty());
    }

    #[test]
    fn cone_contains_sampled_normals() {
        let mut cp = [DVec3::ZERO; 16];
        for j in 0..4 {
            for i in 0..4 {
                let (x, y) = (i as f64 / 3.0, j as f64 / 3.0);
                cp[4 * j + i] = DVec3::new(x, y, 0.3 * (x * 2.0).sin() * y);
            }
        }
        let p = BezierPatch::new(cp);
        let (axis, sin) = normal_cone(&p);
        let cos_half = (1.0 - sin * sin).sqrt();
        for a in 0..=10 {
            for b in 0..=10 {
                let n = p.normal(a as f64 / 10.0, b as f64 / 10.0).expect("regular");
                assert!(n.dot(axis) >= cos_half - 1e-9);
            }
        }
    }
}
