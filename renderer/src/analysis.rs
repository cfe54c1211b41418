//! Surface-quality analysis shading, as class-A surface tools show it (ICEM Surf, Alias,
//! VRED): reflection lines (zebra), highlight lines, curvature false colour, isoparametric
//! lines and draft angle, all from the exact first and second derivatives at the hit
//! ([`crate::geometry::jet`]), never from finite differences or a tessellation.
//!
//! [`Analysis`] is the mode with its settings; [`Scene`](crate::scene::Scene)'s
//! `shading.analysis` turns it on, and [`crate::shade`] then colours every camera ray's first
//! hit by [`shade`] instead of lighting it (no shadow or light rays: an analysis pixel costs
//! a primary ray and one derivative evaluation). Settings that depend on the view (a frame
//! following the camera, a range taken from the visible surfaces, the pixel's footprint) are
//! fixed by [`Analysis::resolve`] before a frame is traced, so the shading itself is a pure
//! function of the hit. Switching modes changes the shading only: the traced geometry stays.

use glam::DVec3;

use crate::camera::Camera;
use crate::geometry::jet::SurfaceJet;
use crate::material::bsdf::Bsdf;
use crate::math::Ray;
use crate::scene::Scene;
use crate::trace_scene::{Hit, HitKind, TraceScene};

/// An analysis mode and its settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Analysis {
    Zebra(Zebra),
    Curvature(CurvatureMap),
    Isoparms(Isoparms),
    Draft(Draft),
    Highlight(Highlight),
}

/// Reflection lines: the surface mirrors an environment of parallel light bars at infinity
/// (Klass 1980, "Correction of local surface irregularities using reflection lines"). The
/// bars run along `frame[0]`; a reflected direction `r` sees a bar where its azimuth about
/// the bars, `phi = atan2(r . e2, r . e1)` (`e1` = `frame[1]`, `e2 = frame[0] x e1`),
/// lies in the first `width` of one of `count` equal periods of the full turn. A kink shows
/// as a break in the stripes, a curvature jump as a kink in them.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Zebra {
    /// Light bars around the full turn.
    pub count: u32,
    /// Lit fraction of each period, in (0, 1).
    pub width: f64,
    /// Bars fixed in the view: `angle` degrees from the camera's up towards its right (and
    /// the phase measured from the direction towards the camera). Else fixed in the world
    /// along `direction`.
    pub follow_camera: bool,
    pub angle: f64,
    pub direction: DVec3,
    /// The bars' direction and the phase's zero, unit and orthogonal (set by
    /// [`Analysis::resolve`]).
    pub frame: [DVec3; 2],
}

/// Highlight lines (Beier & Chen 1994, "Highlight-line algorithm for realtime
/// surface-quality assessment"): a set of parallel light lines, `spacing` apart in the plane
/// through `origin` with normal `plane_normal`, each along `direction`; a surface point `P`
/// with normal `N` lies on the highlight of a line when its normal line `P + l N` meets it.
/// The distance of the normal line to the lines' family is taken as a continuous line
/// index, `h = ((P - origin) . U) / (spacing (D . U))` with `U = direction x N` and `D` the
/// lines' across direction in their plane (`h = k` exactly on the highlight of line `k`);
/// the first `width` of each period is lit. Unlike reflection lines the pattern depends on
/// the surface alone, not on the camera: it stays put on the part as the view moves. Where
/// `|h|` exceeds twice `count` (normals more than 76 degrees from the plane's, whose normal
/// lines meet the plane near the horizon, lines crowding without bound) or the normal lies
/// within 14 degrees of the lines (seeing them end on) it shows grey.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Highlight {
    /// Light lines seen by normals turning through 45 degrees either side of the plane's
    /// normal (sets `spacing` at [`Analysis::resolve`]).
    pub count: u32,
    /// Lit fraction of each period, in (0, 1).
    pub width: f64,
    /// The lines' direction and their plane's normal (made orthogonal at resolve). Zero
    /// picks them from the patches' box at resolve: the plane's normal along its thinnest
    /// axis (a panel's normal, a car's up), the lines along its longest one across that.
    pub direction: DVec3,
    pub plane_normal: DVec3,
    /// Set by [`Analysis::resolve`] from the patches' bounds: the plane a diagonal beyond the
    /// centre along `plane_normal`, the lines `2 diagonal / count` apart.
    pub origin: DVec3,
    pub spacing: f64,
}

/// Which curvature [`CurvatureMap`] shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CurvatureKind {
    Gaussian,
    Mean,
    /// The smaller and the larger principal curvature.
    Min,
    Max,
}

impl CurvatureKind {
    pub const ALL: [CurvatureKind; 4] = [Self::Gaussian, Self::Mean, Self::Min, Self::Max];

    pub fn name(self) -> &'static str {
        match self {
            Self::Gaussian => "gaussian",
            Self::Mean => "mean",
            Self::Min => "min",
            Self::Max => "max",
        }
    }

    pub fn of(self, c: &Curvatures) -> f64 {
        match self {
            Self::Gaussian => c.gaussian,
            Self::Mean => c.mean,
            Self::Min => c.min,
            Self::Max => c.max,
        }
    }

    /// The value's unit: 1/length, or 1/length^2 for the Gaussian curvature.
    pub fn unit(self) -> &'static str {
        if self == Self::Gaussian { "1/length^2" } else { "1/length" }
    }
}

/// Curvature false colour over `range` (blue at its low end, green at zero when the range
/// is symmetric, red at its high end), linear or logarithmic in the magnitude.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CurvatureMap {
    pub kind: CurvatureKind,
    pub range: [f64; 2],
    /// Take the range from the visible surfaces at [`Analysis::resolve`]: symmetric about
    /// zero, to the 95th percentile of the magnitudes seen.
    pub auto: bool,
    /// `sign(x) log10(1 + |x| / c)` with `c` a thousandth of the range's largest magnitude:
    /// three decades of curvature on one scale.
    pub log: bool,
}

/// Isoparametric lines of each patch (a NURBS surface's knot spans are its patches, so
/// their edges are the knot lines) and of its trimmed boundary, `width` pixels wide.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Isoparms {
    /// Lines inside each patch per direction, between its edges.
    pub lines: u32,
    pub width: f64,
    /// A pixel's size at distance `t` is `footprint[0] t + footprint[1]` (perspective, or
    /// parallel); set by [`Analysis::resolve`].
    pub footprint: [f64; 2],
}

/// The draft angle against the pull direction of a mould: `asin(n . pull)` in degrees for
/// the normal on the viewer's side. At least `min_angle`: draws (green); within
/// `+-min_angle`: too steep (yellow); below `-min_angle`: an undercut (red).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Draft {
    pub pull: DVec3,
    pub min_angle: f64,
}

impl Analysis {
    pub const NAMES: [&'static str; 5] = ["zebra", "curvature", "isoparms", "draft", "highlight"];

    /// The mode's default settings by name (one of [`Analysis::NAMES`]).
    pub fn named(name: &str) -> Option<Analysis> {
        Some(match name {
            "zebra" => Analysis::Zebra(Zebra {
                count: 16,
                width: 0.5,
                follow_camera: true,
                angle: 0.0,
                direction: DVec3::Y,
                frame: [DVec3::Y, DVec3::Z],
            }),
            "curvature" => Analysis::Curvature(CurvatureMap {
                kind: CurvatureKind::Mean,
                range: [-1.0, 1.0],
                auto: true,
                log: false,
            }),
            "isoparms" => Analysis::Isoparms(Isoparms { lines: 1, width: 1.0, footprint: [1e-3, 0.0] }),
            "draft" => Analysis::Draft(Draft { pull: DVec3::Y, min_angle: 3.0 }),
            "highlight" => Analysis::Highlight(Highlight {
                count: 16,
                width: 0.5,
                direction: DVec3::ZERO,
                plane_normal: DVec3::ZERO,
                origin: DVec3::ZERO,
                spacing: 1.0,
            }),
            _ => return None,
        })
    }

    pub fn name(&self) -> &'static str {
        match self {
            Analysis::Zebra(_) => "zebra",
            Analysis::Curvature(_) => "curvature",
            Analysis::Isoparms(_) => "isoparms",
            Analysis::Draft(_) => "draft",
            Analysis::Highlight(_) => "highlight",
        }
    }

    /// These settings for a frame of `width x height` through `camera`: the zebra's frame
    /// when it follows the camera, the isoparms' pixel footprint, and an automatic
    /// curvature range from the surfaces `ts` shows (a grid of up to 96 x 72 camera rays).
    pub fn resolve(&self, ts: &TraceScene, camera: &Camera, width: u32, height: u32) -> Analysis {
        let mut a = *self;
        let back = (camera.eye - camera.target).normalize_or(DVec3::Z);
        let right = camera.up.cross(back).normalize_or(DVec3::X);
        let up = back.cross(right);
        match &mut a {
            Analysis::Zebra(z) => {
                let bars = if z.follow_camera {
                    let t = z.angle.to_radians();
                    up * t.cos() + right * t.sin()
                } else {
                    z.direction.normalize_or(DVec3::Y)
                };
                // The phase's zero: towards the camera, made orthogonal to the bars.
                let mut across = back - bars * back.dot(bars);
                if across.length_squared() < 1e-12 {
                    across = bars.any_orthonormal_vector();
                }
                z.frame = [bars, across.normalize()];
            }
            Analysis::Isoparms(i) => {
                let h = height.max(1) as f64;
                let tan = (0.5 * camera.fov_y.to_radians()).tan();
                i.footprint = if camera.orthographic {
                    [0.0, 2.0 * tan * (camera.target - camera.eye).length() / h]
                } else {
                    [2.0 * tan / h, 0.0]
                };
            }
            Analysis::Curvature(c) if c.auto => {
                let m = visible_magnitude(ts, camera, width, height, c.kind);
                c.range = [-m, m];
            }
            Analysis::Highlight(l) => {
                // The patches' box (a scene's ground plane is no part of the design).
                let b = crate::continuity::patch_box(ts);
                let ext = b.extent();
                let axes = [DVec3::X, DVec3::Y, DVec3::Z];
                let thinnest = (0..3).min_by(|&i, &j| ext[i].total_cmp(&ext[j])).unwrap_or(1);
                let m =
                    if l.plane_normal == DVec3::ZERO { axes[thinnest] } else { l.plane_normal.normalize_or(DVec3::Y) };
                let longest = (0..3)
                    .filter(|&i| axes[i].cross(m).length() > 0.5)
                    .max_by(|&i, &j| ext[i].total_cmp(&ext[j]))
                    .unwrap_or(0);
                let e = if l.direction == DVec3::ZERO { axes[longest] } else { l.direction };
                let mut e = e - m * e.dot(m);
                if e.length_squared() < 1e-12 {
                    e = m.any_orthonormal_vector();
                }
                let d = b.diagonal().max(1e-300);
                (l.plane_normal, l.direction) = (m, e.normalize());
                l.origin = b.center() + m * d;
                l.spacing = 2.0 * d / l.count.max(1) as f64;
            }
            Analysis::Curvature(_) | Analysis::Draft(_) => {}
        }
        a
    }

    /// The colour scale of a curvature map: its range and how values map to colours.
    pub fn legend(&self) -> Option<&CurvatureMap> {
        match self {
            Analysis::Curvature(c) => Some(c),
            _ => None,
        }
    }
}

/// The 95th percentile of the magnitude of `kind` over the patch hits of a grid of camera
/// rays (96 x 72 at most); where none curves, the reciprocal of the scene's diagonal.
pub fn visible_magnitude(ts: &TraceScene, camera: &Camera, width: u32, height: u32, kind: CurvatureKind) -> f64 {
    let (gw, gh) = (width.clamp(1, 96), height.clamp(1, 72));
    let frame = camera.frame(gw, gh);
    let mut seen = Vec::with_capacity((gw * gh) as usize);
    for y in 0..gh {
        for x in 0..gw {
            let ray = frame.ray(x as f64 + 0.5, y as f64 + 0.5);
            if let Some(hit) = ts.intersect(&ray)
                && let Some(c) = curvatures_at(ts, &hit, ray.dir)
            {
                let v = kind.of(&c).abs();
                if v.is_finite() {
                    seen.push(v);
                }
            }
        }
    }
    seen.sort_by(f64::total_cmp);
    let fallback = 1.0 / ts.bounds.diagonal().max(1e-300);
    match seen.get(((seen.len() as f64 * 0.95) as usize).min(seen.len().saturating_sub(1))) {
        Some(&m) if m > 0.0 => m,
        _ => fallback,
    }
}

/// Gaussian, mean and principal curvatures at a point, with the principal directions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curvatures {
    pub gaussian: f64,
    pub mean: f64,
    pub min: f64,
    pub max: f64,
    /// Unit tangent directions of `min` and `max` (where the point is not an umbilic: else
    /// any two orthogonal tangents).
    pub min_dir: DVec3,
    pub max_dir: DVec3,
}

/// The curvatures of the surface at `jet`, signed so that a surface bending away from `n`
/// (a unit normal) curves positively: a sphere seen from outside with `n` outward has
/// `1 / r` everywhere. From the fundamental forms (do Carmo, "Differential Geometry of
/// Curves and Surfaces", 3.3): `E, F, G` of `S_u, S_v`, `L, M, N` of the second derivatives
/// along `-n`, the shape operator `I^-1 II` taken to an orthonormal tangent frame and
/// diagonalized there (so `K = k1 k2`, `H = (k1 + k2) / 2`). `None` where the first form is
/// singular (a pole, a collapsed edge).
pub fn curvatures(jet: &SurfaceJet, n: DVec3) -> Option<Curvatures> {
    let (e, f, g) = (jet.du.dot(jet.du), jet.du.dot(jet.dv), jet.dv.dot(jet.dv));
    let det = e * g - f * f;
    if !(det > 1e-24 * (e * g).max(1e-300)) || !det.is_finite() {
        return None;
    }
    let (l, m, nn) = (-jet.duu.dot(n), -jet.duv.dot(n), -jet.dvv.dot(n));
    // The shape operator in the orthonormal tangent frame e1 = S_u / |S_u|, e2 = n x e1: a
    // symmetric [[a, b], [b, c]], whose eigenvalues (a + c) / 2 +- sqrt(((a - c) / 2)^2 + b^2)
    // need no difference of nearly equal squares (exact at umbilics such as a sphere's).
    let e1 = jet.du / e.sqrt();
    let e2 = n.cross(e1);
    // Each frame vector's (du, dv) coordinates: I^-1 (S_u . x, S_v . x).
    let coords = |x: DVec3| {
        let (p, q) = (jet.du.dot(x), jet.dv.dot(x));
        ((g * p - f * q) / det, (e * q - f * p) / det)
    };
    let (c1, c2) = (coords(e1), coords(e2));
    let second = |x: (f64, f64), y: (f64, f64)| l * x.0 * y.0 + m * (x.0 * y.1 + x.1 * y.0) + nn * x.1 * y.1;
    let (a, b, c) = (second(c1, c1), second(c1, c2), second(c2, c2));
    let mean = 0.5 * (a + c);
    let root = (0.5 * (a - c)).hypot(b);
    let (min, max) = (mean - root, mean + root);
    let gaussian = a * c - b * b;
    // The larger curvature's direction at angle theta = atan2(2b, a - c) / 2 from e1.
    let theta = 0.5 * (2.0 * b).atan2(a - c);
    let max_dir = e1 * theta.cos() + e2 * theta.sin();
    let min_dir = n.cross(max_dir);
    Some(Curvatures { gaussian, mean, min, max, min_dir, max_dir })
}

/// The normal curvature of the surface at `jet` along the tangent `w` (any length), signed
/// as [`curvatures`] signs it for the unit normal `n`: `-II(w, w) / I(w, w)` (Euler's
/// curvature of the normal section along `w`). `None` where the first form is singular.
pub fn normal_curvature(jet: &SurfaceJet, n: DVec3, w: DVec3) -> Option<f64> {
    let (e, f, g) = (jet.du.dot(jet.du), jet.du.dot(jet.dv), jet.dv.dot(jet.dv));
    let det = e * g - f * f;
    if !(det > 1e-24 * (e * g).max(1e-300)) || !det.is_finite() || w.length_squared() == 0.0 {
        return None;
    }
    // w's (du, dv) coordinates: I^-1 (S_u . w, S_v . w).
    let (a, b) = (jet.du.dot(w), jet.dv.dot(w));
    let (p, q) = ((g * a - f * b) / det, (e * b - f * a) / det);
    let second = jet.duu.dot(n) * p * p + 2.0 * jet.duv.dot(n) * p * q + jet.dvv.dot(n) * q * q;
    let first = e * p * p + 2.0 * f * p * q + g * q * q;
    (first > 0.0).then(|| -second / first)
}

/// The jet and unit normal of a patch hit (`None` for triangles, which carry no curvature).
pub fn jet_at(ts: &TraceScene, hit: &Hit) -> Option<(SurfaceJet, DVec3)> {
    let HitKind::Patch { patch, u, v, .. } = hit.kind else { return None };
    let p = &ts.patches[patch as usize];
    let n = p.normal(u, v)?;
    Some((p.eval_jet(u, v), n))
}

/// The curvatures at a hit seen along `dir`, signed for the normal on the viewer's side.
pub fn curvatures_at(ts: &TraceScene, hit: &Hit, dir: DVec3) -> Option<Curvatures> {
    let (jet, n) = jet_at(ts, hit)?;
    curvatures(&jet, if n.dot(dir) > 0.0 { -n } else { n })
}

/// What the analysis shows where a ray meets nothing.
pub const BACKGROUND: DVec3 = DVec3::new(0.05, 0.05, 0.06);

/// The colour of a camera ray under analysis `a` (resolved), `hit` its first hit. A shadow
/// catcher (a stage's ground, no part of the design) shows as the background.
pub fn shade(a: &Analysis, ts: &TraceScene, scene: &Scene, ray: &Ray, hit: Option<&Hit>) -> DVec3 {
    let Some(hit) = hit else { return BACKGROUND };
    let dir = ray.dir.normalize();
    let s = ts.surface(hit);
    if matches!(scene.shading.material(s.material).bsdf, Bsdf::ShadowCatcher { .. }) {
        return BACKGROUND;
    }
    let n = if s.normal.dot(dir) > 0.0 { -s.normal } else { s.normal };
    let lit = 0.3 + 0.7 * n.dot(-dir).clamp(0.0, 1.0);
    match a {
        Analysis::Zebra(z) => {
            if zebra_lit(z, dir, n) {
                DVec3::splat(0.92)
            } else {
                DVec3::splat(0.03)
            }
        }
        Analysis::Curvature(c) => match curvatures_at(ts, hit, dir) {
            Some(k) => ramp(c.position(c.kind.of(&k))) * lit,
            None => DVec3::splat(0.5) * lit,
        },
        Analysis::Isoparms(i) => {
            let base = DVec3::splat(0.8) * lit;
            match isoparm(i, ts, hit, ray) {
                Some(Line::Edge) => DVec3::new(0.05, 0.2, 0.85),
                Some(Line::Inner) => DVec3::splat(0.25),
                None => base,
            }
        }
        Analysis::Draft(d) => {
            let angle = draft_angle(n, d.pull);
            let c = if angle >= d.min_angle {
                DVec3::new(0.15, 0.75, 0.2)
            } else if angle > -d.min_angle {
                DVec3::new(0.95, 0.8, 0.1)
            } else {
                DVec3::new(0.85, 0.12, 0.1)
            };
            c * lit
        }
        Analysis::Highlight(l) => match highlight_index(l, hit.point, n) {
            // Past 76 degrees from the plane's normal (tan = 4) the lines crowd towards the
            // horizon, and within 14 degrees of the lines' direction the normal line sees
            // them end on: either would alias to noise, so a flat grey there.
            Some(h) if h.abs() > 2.0 * l.count.max(1) as f64 || l.direction.cross(n).length() < 0.25 => {
                DVec3::splat(0.3) * lit
            }
            Some(h) if h.rem_euclid(1.0) < l.width => DVec3::splat(0.92),
            _ => DVec3::splat(0.03),
        },
    }
}

/// The continuous highlight-line index of the surface point `p` with unit normal `n`
/// ([`Highlight`]): an integer `k` where the normal line meets light line `k`. `None` where
/// the normal line runs along the lines' plane or the lines (it meets none of them).
pub fn highlight_index(l: &Highlight, p: DVec3, n: DVec3) -> Option<f64> {
    let across = l.plane_normal.cross(l.direction);
    let u = l.direction.cross(n);
    let denom = l.spacing * across.dot(u);
    let h = (p - l.origin).dot(u) / denom;
    (denom.abs() > 1e-12 * l.spacing * u.length().max(1e-300) && h.is_finite()).then_some(h)
}

/// The reflected direction's azimuth about the bars, in `[0, 2 pi)`.
pub fn zebra_phase(z: &Zebra, dir: DVec3, n: DVec3) -> f64 {
    let r = dir - n * (2.0 * dir.dot(n));
    let [bars, e1] = z.frame;
    let e2 = bars.cross(e1);
    r.dot(e2).atan2(r.dot(e1)).rem_euclid(std::f64::consts::TAU)
}

/// Whether a ray along `dir` meeting the surface of unit normal `n` sees a light bar.
pub fn zebra_lit(z: &Zebra, dir: DVec3, n: DVec3) -> bool {
    let period = zebra_phase(z, dir, n) * z.count.max(1) as f64 / std::f64::consts::TAU;
    period.fract() < z.width
}

/// The draft angle in degrees of the unit normal `n` against the pull direction.
pub fn draft_angle(n: DVec3, pull: DVec3) -> f64 {
    n.dot(pull.normalize_or(DVec3::Y)).clamp(-1.0, 1.0).asin().to_degrees()
}

impl CurvatureMap {
    /// Where `x` falls on the colour scale, in `[0, 1]`.
    pub fn position(&self, x: f64) -> f64 {
        let [lo, hi] = self.range;
        let g = |v: f64| {
            if self.log {
                let c = lo.abs().max(hi.abs()).max(1e-300) * 1e-3;
                v.signum() * (1.0 + v.abs() / c).log10()
            } else {
                v
            }
        };
        let (a, b) = (g(lo), g(hi));
        if !(b > a) {
            return 0.5;
        }
        ((g(x) - a) / (b - a)).clamp(0.0, 1.0)
    }

    /// The value at scale position `t` (the inverse of [`CurvatureMap::position`]).
    pub fn value_at(&self, t: f64) -> f64 {
        let [lo, hi] = self.range;
        if !self.log {
            return lo + (hi - lo) * t;
        }
        let c = lo.abs().max(hi.abs()).max(1e-300) * 1e-3;
        let g = |v: f64| v.signum() * (1.0 + v.abs() / c).log10();
        let y = g(lo) + (g(hi) - g(lo)) * t;
        y.signum() * (10f64.powf(y.abs()) - 1.0) * c
    }
}

/// The false-colour scale: blue, cyan, green, yellow, red over `[0, 1]`.
pub fn ramp(t: f64) -> DVec3 {
    const STOPS: [DVec3; 5] = [
        DVec3::new(0.05, 0.1, 0.9),
        DVec3::new(0.0, 0.75, 0.9),
        DVec3::new(0.1, 0.8, 0.15),
        DVec3::new(0.95, 0.85, 0.05),
        DVec3::new(0.9, 0.08, 0.05),
    ];
    let x = t.clamp(0.0, 1.0) * 4.0;
    let i = (x as usize).min(3);
    STOPS[i].lerp(STOPS[i + 1], x - i as f64)
}

/// Which isoparametric line a hit lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Line {
    /// A patch's edge (a knot line of its NURBS surface) or its trimmed boundary.
    Edge,
    /// One of the lines between.
    Inner,
}

/// The line a hit lies on, if any: within half the line width (in pixels, at the hit's
/// distance, converted to parameter units by `|S_u|` and `|S_v|`) of `u` or `v` at
/// `k / (lines + 1)`, or of the patch's trimmed boundary.
pub fn isoparm(i: &Isoparms, ts: &TraceScene, hit: &Hit, ray: &Ray) -> Option<Line> {
    let HitKind::Patch { patch, u, v, .. } = hit.kind else { return None };
    let d = ts.patches[patch as usize].eval_derivs(u, v);
    let pixel = i.footprint[0] * hit.t * ray.dir.length() + i.footprint[1];
    let half = 0.5 * i.width * pixel;
    let n = (i.lines + 1) as f64;
    let mut best = None;
    for (x, speed) in [(u, d.du.length()), (v, d.dv.length())] {
        if speed <= 0.0 {
            continue;
        }
        let w = half / speed;
        if x < w || 1.0 - x < w {
            return Some(Line::Edge);
        }
        let k = (x * n).round() / n;
        if (x - k).abs() < w {
            best = Some(Line::Inner);
        }
    }
    // The trimmed boundary: within half a line of a point the trim cuts away, along u or v.
    if let Some(m) = ts.trims.patch(patch as usize) {
        let (du, dv) = (half / d.du.length().max(1e-300), half / d.dv.length().max(1e-300));
        let near = [(u + du, v), (u - du, v), (u, v + dv), (u, v - dv)];
        let inside = |x: f64| (0.0..=1.0).contains(&x);
        if near.iter().any(|&(a, b)| inside(a) && inside(b) && !ts.trims.keeps(m, a, b)) {
            return Some(Line::Edge);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bezier_patch::BezierPatch;
    use crate::geometry::patch::Patch;
    use crate::geometry::rational_patch::RationalPatch;

    const S: f64 = std::f64::consts::FRAC_1_SQRT_2;

    /// Relative agreement to `tol` (absolute where the value is zero).
    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(if b == 0.0 { 1.0 } else { 0.0 })
    }

    /// An octant of the sphere of radius `r`: the meridian's quarter arc (rational
    /// quadratic) revolved by a quarter arc, a biquadratic rational patch.
    fn sphere_octant(r: f64) -> RationalPatch {
        let meridian = [(DVec3::new(r, 0.0, 0.0), 1.0), (DVec3::new(r, 0.0, r), S), (DVec3::new(0.0, 0.0, r), 1.0)];
        let turn = [(1.0, 0.0, 1.0), (1.0, 1.0, S), (0.0, 1.0, 1.0)];
        let mut cp = Vec::new();
        for (c, s, wj) in turn {
            for (p, wi) in meridian {
                let q = DVec3::new(p.x * c, p.x * s, p.z);
                let w = wi * wj;
                cp.push((q * w).extend(w));
            }
        }
        RationalPatch::new([2, 2], cp).expect("sphere")
    }

    /// A quarter of the cylinder of radius `r` about z, `h` tall: rational 2 x 1.
    fn cylinder_quarter(r: f64, h: f64) -> RationalPatch {
        let arc = [(DVec3::new(r, 0.0, 0.0), 1.0), (DVec3::new(r, r, 0.0), S), (DVec3::new(0.0, r, 0.0), 1.0)];
        let mut cp = Vec::new();
        for z in [0.0, h] {
            for (p, w) in arc {
                cp.push(((p + DVec3::Z * z) * w).extend(w));
            }
        }
        RationalPatch::new([2, 1], cp).expect("cylinder")
    }

    /// `z = a x^2 + b x y + c y^2` over `[0, 1]^2` as a bicubic (control points by the
    /// polar form: `x^2 -> i (i - 1) / 6`, `x y -> i j / 9`).
    fn saddle(a: f64, b: f64, c: f64) -> BezierPatch {
        let mut cp = [DVec3::ZERO; 16];
        for j in 0..4 {
            for i in 0..4 {
                let (fi, fj) = (i as f64, j as f64);
                let z = a * fi * (fi - 1.0) / 6.0 + b * fi * fj / 9.0 + c * fj * (fj - 1.0) / 6.0;
                cp[4 * j + i] = DVec3::new(fi / 3.0, fj / 3.0, z);
            }
        }
        BezierPatch::new(cp)
    }

    const POINTS: [(f64, f64); 5] = [(0.5, 0.5), (0.1, 0.8), (0.9, 0.3), (0.33, 0.02), (0.7, 0.95)];

    #[test]
    fn a_spheres_curvatures_are_one_over_its_radius() {
        for r in [0.01, 1.0, 250.0] {
            let p = Patch::Rational(sphere_octant(r));
            for (u, v) in POINTS {
                let j = p.eval_jet(u, v);
                assert!(close(j.p.length(), r, 1e-12), "on the sphere");
                let out = j.p / r;
                let k = curvatures(&j, out).expect("regular");
                for (what, got, want) in [
                    ("K", k.gaussian, 1.0 / (r * r)),
                    ("H", k.mean, 1.0 / r),
                    ("k1", k.min, 1.0 / r),
                    ("k2", k.max, 1.0 / r),
                ] {
                    assert!(close(got, want, 1e-9), "r {r} at ({u}, {v}): {what} {got} against {want}");
                }
                // Seen from inside, the signs turn.
                let inside = curvatures(&j, -out).expect("regular");
                assert!(close(inside.mean, -1.0 / r, 1e-9) && close(inside.gaussian, 1.0 / (r * r), 1e-9));
            }
        }
    }

    #[test]
    fn a_cylinders_curvatures_are_zero_and_one_over_its_radius() {
        let r = 0.35;
        let p = Patch::Rational(cylinder_quarter(r, 2.0));
        for (u, v) in POINTS {
            let j = p.eval_jet(u, v);
            let out = DVec3::new(j.p.x, j.p.y, 0.0) / r;
            let k = curvatures(&j, out).expect("regular");
            assert!(k.gaussian.abs() < 1e-9 / (r * r), "K = {}", k.gaussian);
            assert!(close(k.mean, 0.5 / r, 1e-9), "H = {}", k.mean);
            assert!(close(k.max, 1.0 / r, 1e-9) && k.min.abs() < 1e-9 / r, "{} {}", k.min, k.max);
            // The straight direction is the axis, the curved one around it.
            assert!(k.min_dir.cross(DVec3::Z).length() < 1e-9, "min along the axis: {}", k.min_dir);
            assert!(k.max_dir.dot(DVec3::Z).abs() < 1e-9);
        }
    }

    #[test]
    fn a_saddles_curvatures_match_the_graphs_formulas() {
        let (a, b, c) = (0.3, 1.0, -0.45);
        let p = Patch::Bicubic(saddle(a, b, c));
        for (u, v) in POINTS {
            let j = p.eval_jet(u, v);
            let (x, y) = (u, v);
            let (fx, fy) = (2.0 * a * x + b * y, b * x + 2.0 * c * y);
            let (fxx, fxy, fyy) = (2.0 * a, b, 2.0 * c);
            let w = 1.0 + fx * fx + fy * fy;
            let gaussian = (fxx * fyy - fxy * fxy) / (w * w);
            // Upward normal: the graph's mean curvature, negated by our sign (bending away).
            let mean = -((1.0 + fy * fy) * fxx - 2.0 * fx * fy * fxy + (1.0 + fx * fx) * fyy) / (2.0 * w.powf(1.5));
            let up = DVec3::new(-fx, -fy, 1.0).normalize();
            let k = curvatures(&j, up).expect("regular");
            assert!(close(k.gaussian, gaussian, 1e-9), "K {} against {gaussian}", k.gaussian);
            assert!(close(k.mean, mean, 1e-9), "H {} against {mean}", k.mean);
            let root = (mean * mean - gaussian).sqrt();
            assert!(close(k.min, mean - root, 1e-9) && close(k.max, mean + root, 1e-9));
            assert!(k.gaussian < 0.0, "a saddle");
        }
    }

    #[test]
    fn the_colour_scale_runs_blue_green_red_and_inverts() {
        let lin = CurvatureMap { kind: CurvatureKind::Mean, range: [-2.0, 2.0], auto: false, log: false };
        assert_eq!(lin.position(0.0), 0.5);
        assert_eq!(lin.position(-5.0), 0.0);
        assert!(ramp(0.0).z > 0.8 && ramp(0.5).y > 0.7 && ramp(1.0).x > 0.8);
        let log = CurvatureMap { log: true, ..lin };
        for t in [0.0, 0.1, 0.37, 0.5, 0.8, 1.0] {
            assert!((log.position(log.value_at(t)) - t).abs() < 1e-12);
            assert!((lin.position(lin.value_at(t)) - t).abs() < 1e-12);
        }
        // The log scale spreads small curvatures: a hundredth of the range is far from zero.
        assert!(log.position(0.02) > 0.65 && lin.position(0.02) < 0.51);
    }

    #[test]
    fn highlight_lines_on_a_cylinder_fall_where_the_closed_form_puts_them() {
        // Light lines along the axis of a cylinder of radius r about z, in the plane x = H.
        // A point at angle theta has its normal line through the axis, meeting the plane at
        // y = H tan(theta): it lies on the highlight of line k where H tan(theta) = k s,
        // whatever r and z, and whoever looks.
        let (r, big_h, s) = (0.35, 3.0, 0.25);
        let l = Highlight {
            count: 0,
            width: 0.5,
            direction: DVec3::Z,
            plane_normal: DVec3::X,
            origin: DVec3::new(big_h, 0.0, 0.0),
            spacing: s,
        };
        let p = Patch::Rational(cylinder_quarter(r, 2.0));
        for (u, v) in POINTS {
            let j = p.eval_jet(u, v);
            let n = p.normal(u, v).expect("regular");
            let theta = j.p.y.atan2(j.p.x);
            let want = big_h * theta.tan() / s;
            let h = highlight_index(&l, j.p, n).expect("meets the plane");
            assert!(close(h.abs(), want, 1e-9), "at theta {theta}: {h} against {want}");
            assert_eq!(highlight_index(&l, j.p, -n), Some(h), "either side's normal");
        }
        // The highlight of line k: the boundary angles atan(k s / H), lit just past each.
        for k in 1..8 {
            let theta = (k as f64 * s / big_h).atan();
            for (d, inside) in [(1e-7, true), (-1e-7, false)] {
                let t = theta + d;
                let (q, n) = (DVec3::new(r * t.cos(), r * t.sin(), 0.7), DVec3::new(t.cos(), t.sin(), 0.0));
                let h = highlight_index(&l, q, n).expect("meets the plane").abs();
                assert_eq!(h.rem_euclid(1.0) < 0.5, inside, "line {k}, {d:+e} rad: index {h}");
            }
        }
        // A normal along the lines meets none of them.
        assert_eq!(highlight_index(&l, DVec3::ZERO, DVec3::Z), None);
    }

    #[test]
    fn highlight_lines_stay_on_the_surface_from_any_view() {
        // A shallow saddle, resolved and traced: each of several surface points seen along three
        // different rays shows the same highlight colour, and both stripes are seen.
        use crate::scene::{Geometry, ScenePatch};
        use crate::trace_scene::GeometrySettings;
        let patches = vec![ScenePatch { patch: Patch::Bicubic(saddle(0.15, 0.3, -0.2)), material: 0 }];
        let scene = Scene::from(Geometry { patches, ..Default::default() });
        let ts = TraceScene::build(&scene, &GeometrySettings::default());
        let camera = Camera::look_at(DVec3::new(0.5, -2.0, 2.0), DVec3::new(0.5, 0.5, 0.0), DVec3::Z, 40.0);
        let a = Analysis::named("highlight").expect("mode").resolve(&ts, &camera, 64, 48);
        let Analysis::Highlight(l) = a else { unreachable!() };
        assert_eq!(l.plane_normal, DVec3::Z, "the saddle's box is thinnest along z");
        let mut colours = Vec::new();
        for i in 0..7 {
            for j in 0..7 {
                let target = ts.patches[0].eval(0.1 + 0.13 * i as f64, 0.1 + 0.13 * j as f64);
                let seen: Vec<DVec3> =
                    [DVec3::new(0.3, -0.5, 1.0), DVec3::new(-0.6, 0.2, 0.8), DVec3::new(0.1, 0.7, 0.9)]
                        .iter()
                        .map(|d| {
                            let d = d.normalize();
                            let ray = Ray::new(target + d * 3.0, -d);
                            let hit = ts.intersect(&ray).expect("the saddle");
                            assert!((hit.point - target).length() < 1e-9, "the point aimed at");
                            shade(&a, &ts, &scene, &ray, Some(&hit))
                        })
                        .collect();
                assert!(seen.iter().all(|c| *c == seen[0]), "one colour from every view: {seen:?}");
                colours.push(seen[0]);
            }
        }
        assert!(colours.contains(&DVec3::splat(0.92)) && colours.contains(&DVec3::splat(0.03)), "{colours:?}");
    }

    #[test]
    fn draft_angles_are_signed_against_the_pull() {
        assert!((draft_angle(DVec3::Y, DVec3::Y) - 90.0).abs() < 1e-12);
        assert!(draft_angle(DVec3::X, DVec3::Y).abs() < 1e-12);
        let n = DVec3::new(5f64.to_radians().cos(), -5f64.to_radians().sin(), 0.0);
        assert!((draft_angle(n, DVec3::Y) + 5.0).abs() < 1e-9);
    }

    #[test]
    fn homogeneous_weights_do_not_change_a_polynomial_patchs_jet() {
        // The saddle as a rational patch with all weights 2 (the same surface): same jet.
        let b = saddle(0.3, 1.0, -0.45);
        let r = Patch::Rational(
            RationalPatch::new([3, 3], b.cp.iter().map(|q| (*q * 2.0).extend(2.0)).collect()).expect("net"),
        );
        let b = Patch::Bicubic(b);
        let (x, y) = (b.eval_jet(0.4, 0.7), r.eval_jet(0.4, 0.7));
        assert!(
            (x.duu - y.duu).length() < 1e-12 && (x.duv - y.duv).length() < 1e-12 && (x.dvv - y.dvv).length() < 1e-12
        );
    }
}
