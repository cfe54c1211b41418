//! Sub-patches: rectangles of a patch's parameter domain, each with tight bounds and a cone
//! bounding its normals, made by flatness-driven or fixed-level subdivision.

use glam::{DVec3, Vec3};

use crate::geometry::patch::Patch;
use crate::geometry::surface::{BezierSurface, NormalGrid};
use crate::math::{Aabb, edge_lengths};

/// How patches are split into sub-patches.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// deviation from their bilinear patch, [`crate::geometry::surface::net_flatness`]),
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
const HIGH_DEGREE_FLATNESS: f64 = 2.5e-4;

/// Pieces lie within this fraction of their width (the shorter pair of edges' mean) of their
/// corners' hull: the corner test lets through every ray within a piece's slack of it, which
/// around a long strip bent along its length is a band far wider than the strip (bladex_upper's
/// 5,753 patches, strips 1e-3 wide with a slack of 0.23, sent 18.6 pieces a random ray to
/// Newton, 16.6 of them to fail there). Cut short, such strips lie close to their corners.
const THIN_FLATNESS: f64 = 1.0;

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
/// instructions for 2 x 19,200 rays, in 2.12 MB (3.90). The cap was 2e-3, tuned on camera
/// rays alone; random rays, whose misses near a loose piece end in the fallback, asked for
/// 2.5e-4 (car body: random -27 %, camera -31 %, shadow -48 %, 12 -> 17 MB with the nets).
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
    let (len_u, len_v) = edge_lengths(&piece.corners());
    let flatness = piece.flatness();
    let flat = flatness <= tol && flatness <= THIN_FLATNESS * 0.5 * len_u.min(len_v);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bezier_patch::BezierPatch;

    #[test]
    fn a_thin_strip_bent_along_its_length_is_cut_until_it_lies_close_to_its_corners() {
        // 8 long, 1e-3 wide, bowed 0.3 out of its plane along its length: flat enough for the
        // patch's size (0.3 < 0.02 x 8.0 x 2), far too loose for a strip that narrow.
        let strip = BezierPatch::new(std::array::from_fn(|k| {
            let (i, j) = (k % 4, k / 4);
            DVec3::new(8.0 * i as f64 / 3.0, 1e-3 * j as f64 / 3.0, if i == 1 || i == 2 { 0.4 } else { 0.0 })
        }));
        let mut out = Vec::new();
        split_patch(0, &Patch::Bicubic(strip), Subdivision::default(), 8.0, &mut out);
        assert!(out.len() >= 16, "{} pieces", out.len());
        let area: f64 = out.iter().map(|b| ((b.sub.u1 - b.sub.u0) * (b.sub.v1 - b.sub.v0)) as f64).sum();
        assert!((area - 1.0).abs() < 1e-12, "the pieces cover the patch: {area}");
        for b in &out {
            assert!(b.sub.slack <= 1.001e-3, "slack {} on u {}..{}", b.sub.slack, b.sub.u0, b.sub.u1);
            assert_eq!((b.sub.v0, b.sub.v1), (0.0, 1.0), "cut across its length only");
        }
    }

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
}
